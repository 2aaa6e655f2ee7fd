"""Running a real ``olga serve --headless`` for tests: on 127.0.0.1, a free port, a private
runtime folder for its token, and ``--max-time`` so that it always stops by itself."""

from __future__ import annotations

import json
import os
import re
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest


class ServerProcess:
    def __init__(self, runtime: Path, *extra: str, max_time: float = 240.0):
        runtime.mkdir(mode=0o700, parents=True, exist_ok=True)
        os.chmod(runtime, 0o700)
        self.env = dict(os.environ, XDG_RUNTIME_DIR=str(runtime))
        self.runtime = runtime
        self.log_path = runtime / "server.log"
        self._log = open(self.log_path, "w")  # noqa: SIM115 - closed in stop()
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "olga.cli", "serve", "--headless", "--port", "0",
             "--max-time", str(max_time), *extra],
            stdout=subprocess.DEVNULL, stderr=self._log, env=self.env)
        self.port = self._wait_port()
        self.token = (runtime / "olga" / f"server-{self.port}.token").read_text().strip()

    def _wait_port(self, timeout: float = 120.0) -> int:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            m = re.search(r"listening on 127\.0\.0\.1:(\d+)", self.log())
            if m:
                return int(m.group(1))
            if self.proc.poll() is not None:
                raise RuntimeError(f"olga serve exited with {self.proc.returncode}:\n{self.log()}")
            time.sleep(0.1)
        raise RuntimeError(f"olga serve did not start:\n{self.log()}")

    def log(self) -> str:
        return self.log_path.read_text(errors="replace")

    def alive(self) -> bool:
        return self.proc.poll() is None

    def agent(self, **kw):
        from olga.client import Agent

        return Agent(self.port, token=self.token, **kw)

    def raw(self, authenticate: bool = True) -> RawClient:
        c = RawClient(self.port)
        if authenticate:
            c.send({"token": self.token})
            reply = c.recv()
            assert reply["ok"], reply
        return c

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._log.close()


class RawClient:
    """A bare socket speaking the protocol line by line (for what olga.client never sends)."""

    def __init__(self, port: int, timeout: float = 30.0):
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=timeout)
        self.buf = b""

    def send_bytes(self, data: bytes) -> None:
        self.sock.sendall(data)

    def send(self, obj) -> None:
        self.sock.sendall((json.dumps(obj) + "\n").encode())

    def recv(self) -> dict | None:
        """The next message, None if the server closed the connection."""
        while b"\n" not in self.buf:
            try:
                data = self.sock.recv(65536)
            except ConnectionResetError:
                return None
            if not data:
                return None
            self.buf += data
        line, self.buf = self.buf.split(b"\n", 1)
        return json.loads(line)

    def reply(self) -> dict | None:
        """The next reply (events skipped)."""
        while True:
            msg = self.recv()
            if msg is None or "event" not in msg:
                return msg

    def closed_by_server(self, timeout: float = 10.0) -> bool:
        self.sock.settimeout(timeout)
        try:
            while True:
                data = self.sock.recv(65536)
                if not data:
                    return True
        except ConnectionResetError:
            return True
        except TimeoutError:
            return False

    def close(self) -> None:
        self.sock.close()


def server_fixture():
    """A module-scoped ``server`` fixture: one :class:`ServerProcess` for the tests of a module,
    stopped after the last (``server = server_fixture()`` at the module's top level)."""

    @pytest.fixture(scope="module")
    def server(tmp_path_factory):
        srv = ServerProcess(tmp_path_factory.mktemp("runtime"))
        yield srv
        srv.stop()

    return server
