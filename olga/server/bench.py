"""``olga bench serve [--json]``: many clients at once against a real ``olga serve``.

Starts ``olga serve --headless`` on 127.0.0.1 (a free port, a private runtime folder for its
token, a time limit so it always ends), makes Olga speak and keeps idle life on, then
``clients`` clients each send ``commands`` requests one after the other (a reply each before
the next), every request with its own id and a result that can be checked.  Figures: replies
lost, duplicated or wrong (all must be 0), latency per request measured by the client (p50,
p99, max), requests per second, and the animation loop's frame rate during the load
(``olga::stats``: median over its last 120 frames) against its target.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

SPEECH = ("I am Olga, and I can tell you about microwave ovens. This one is the cheapest, "
          "that one is the most powerful, and the one on the left has the biggest volume. "
          "Ask me anything about them while I keep talking to you.")


def start_server(runtime: Path, max_time: float = 600.0, *extra: str):
    """``(process, port, token)`` of a headless server (its log in ``runtime/server.log``)."""
    runtime.mkdir(mode=0o700, parents=True, exist_ok=True)
    os.chmod(runtime, 0o700)
    env = dict(os.environ, XDG_RUNTIME_DIR=str(runtime))
    log = open(runtime / "server.log", "w")  # noqa: SIM115 - the process owns it
    proc = subprocess.Popen([sys.executable, "-m", "olga.cli", "serve", "--headless", "--port",
                             "0", "--max-time", str(max_time), *extra],
                            stdout=subprocess.DEVNULL, stderr=log, env=env)
    end = time.monotonic() + 180
    while time.monotonic() < end:
        text = (runtime / "server.log").read_text(errors="replace")
        m = re.search(r"listening on 127\.0\.0\.1:(\d+)", text)
        if m:
            port = int(m.group(1))
            token = (runtime / "olga" / f"server-{port}.token").read_text().strip()
            return proc, port, token
        if proc.poll() is not None:
            raise RuntimeError(f"olga serve exited ({proc.returncode}):\n{text}")
        time.sleep(0.1)
    proc.kill()
    raise RuntimeError("olga serve did not start within 180 s")


def load(port: int, token: str, clients: int = 50, commands: int = 200) -> dict:
    """Run the load against a server; the figures as a dict."""
    import numpy as np

    from olga.client import Agent, AgentError

    agents = [Agent(port, token=token, events=(), name=f"bench-{i}") for i in range(clients)]
    speaker = Agent(port, token=token, events=("speech",), name="bench-speaker")
    speaker.run_tcl("olga::idle on")
    speaker.run_tcl(f"proc talk {{}} {{olga::say {{{SPEECH}}} -command talk}}; talk")
    time.sleep(2.5)  # the loop speaks for a while: its frame rate without the load
    before = dict(_pairs(speaker.run_tcl("olga::stats")))
    latencies: list[list[float]] = [[] for _ in range(clients)]
    wrong: list[str] = []
    barrier = threading.Barrier(clients)

    def work(k: int) -> None:
        agent = agents[k]
        barrier.wait()
        for i in range(commands):
            n = k * 100000 + i
            script = (f"expr {{{n} * 7}}" if i % 3 else
                      "olga::param jaw_rotation" if i % 2 else f"set ::n{i % 10} {n}")
            t0 = time.perf_counter()
            try:
                reply = agent.request(tcl=script)
            except AgentError as exc:
                wrong.append(f"client {k} request {i}: {exc}")
                continue
            latencies[k].append(time.perf_counter() - t0)
            expect = str(n * 7) if i % 3 else None if i % 2 else str(n)
            if not reply.get("ok") or (expect is not None and reply.get("result") != expect):
                wrong.append(f"client {k} request {i}: {reply}")

    threads = [threading.Thread(target=work, args=(k,)) for k in range(clients)]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    elapsed = time.perf_counter() - t0
    stats = dict(_pairs(speaker.run_tcl("olga::stats")))
    saying = speaker.run_tcl("olga::saying")
    speaker.run_tcl("rename talk {}; olga::stop")
    for a in agents + [speaker]:
        a.close()
    lat = np.asarray([x for per in latencies for x in per]) * 1000.0
    got = int(lat.size)
    fps = float(stats.get("fps", 0.0))
    return {
        "clients": clients, "commands_each": commands, "requests": clients * commands,
        "replies": got, "lost": clients * commands - got - len(wrong), "wrong": len(wrong),
        "wrong_examples": wrong[:3],
        "p50_ms": round(float(np.percentile(lat, 50)), 3) if got else None,
        "p99_ms": round(float(np.percentile(lat, 99)), 3) if got else None,
        "max_ms": round(float(lat.max()), 3) if got else None,
        "requests_per_s": round(got / elapsed, 1),
        "elapsed_s": round(elapsed, 2),
        "speaking_during_load": saying == "1",
        "fps": fps, "fps_target": 60.0, "fps_ratio": round(fps / 60.0, 3),
        "fps_before_load": float(before.get("fps", 0.0)),
        "frame_period_ms": float(stats.get("period_ms", 0.0)),
        "tick_ms": float(stats.get("tick_ms", 0.0)),
        "load_average": round(os.getloadavg()[0], 2),
    }


def _pairs(tcl_dict: str):
    words = tcl_dict.split()
    for i in range(0, len(words) - 1, 2):
        try:
            yield words[i], float(words[i + 1])
        except ValueError:
            yield words[i], words[i + 1]


def run(as_json: bool = False, clients: int = 50, commands: int = 200) -> dict:
    with tempfile.TemporaryDirectory(prefix="olga-bench-") as tmp:
        proc, port, token = start_server(Path(tmp) / "runtime")
        try:
            result = load(port, token, clients, commands)
        finally:
            proc.terminate()
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
        result["server_exit"] = proc.returncode
    if not as_json:
        print(f"olga serve under load: {clients} clients x {commands} requests "
              f"(load average {result['load_average']})")
        print(f"  animation loop before the load: {result['fps_before_load']:.1f} fps")
        print(f"  replies {result['replies']}/{result['requests']}, lost {result['lost']}, "
              f"wrong {result['wrong']}")
        print(f"  latency p50 {result['p50_ms']} ms, p99 {result['p99_ms']} ms, "
              f"max {result['max_ms']} ms; {result['requests_per_s']} requests/s")
        print(f"  animation loop {result['fps']:.1f} fps of {result['fps_target']:.0f} "
              f"({100 * result['fps_ratio']:.0f} %), speaking: {result['speaking_during_load']}")
    return result
