"""``olga batch JOBS.jsonl``: the job list checked up front, jobs on spawned worker processes
(or a Dask LocalCluster), atomic outputs, resumed from the manifest, failures reported.

Real eSpeak NG, real EGL offscreen rendering in the workers, real PyAV; the texts are short and
the frames small (64 x 48) so a job takes a second or two on an idle machine."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import wave
from pathlib import Path

import numpy as np
import pytest

from olga import cli
from olga.batch import jobs as joblist
from olga.errors import OlgaError

ROOT = Path(__file__).resolve().parent.parent
SMALL = {"width": 64, "height": 48, "fps": 20}


def write_jobs(folder: Path, jobs: list, name: str = "jobs.jsonl") -> Path:
    path = folder / name
    path.write_text("".join((j if isinstance(j, str) else json.dumps(j)) + "\n" for j in jobs))
    return path


def olga_batch(*argv, env=None, **kw) -> subprocess.CompletedProcess:
    full_env = {**os.environ, "EGL_PLATFORM": "surfaceless", **(env or {})}
    return subprocess.run([sys.executable, "-m", "olga.cli", "batch", *map(str, argv)],
                          capture_output=True, text=True, env=full_env, timeout=600, **kw)


def wav_samples(path) -> tuple[int, int]:
    with wave.open(str(path)) as w:
        return w.getnframes(), w.getframerate()


def leftovers(folder: Path) -> list[str]:
    """Temporary files of an atomic write (``.NAME.XXXX.tmp`` and the like)."""
    return sorted(p.name for p in folder.rglob(".*") if p.is_file())


# -- the job list, checked before anything runs -------------------------------------------------

def test_every_bad_line_is_reported_with_its_line_number_and_field(tmp_path):
    (tmp_path / "out").mkdir()
    path = write_jobs(tmp_path, [
        {"text": "Fine.", "outputs": ["out/ok.wav"]},
        '{"text": "no closing brace", "outputs": ["out/a.wav"]',
        {"text": "no outputs"},
        '{"text": "Hi.", "rate": NaN, "outputs": ["out/b.wav"]}',
        {"text": "Hi.", "colour": "red", "outputs": ["out/c.wav"]},
        {"text": "Hi.", "rate": "fast", "outputs": ["out/d.wav"]},
        {"text": "Hi.", "pitch": 500, "outputs": ["out/e.wav"]},
        {"text": "Hi.", "outputs": ["out/f.xyz"]},
        {"text": "Hi.", "outputs": ["out/ok.wav"]},
        {"audio": "missing.wav", "outputs": ["out/g.json"]},
        {"text": "Hi.", "outputs": ["nofolder/h.wav"]},
        {"text": "Hi.", "width": 65, "outputs": ["out/i.mp4"]},
        "[1, 2]",
        '{"text": "Hi.", "text": "twice", "outputs": ["out/j.wav"]}',
        {"text": "  ", "outputs": ["out/k.wav"]},
        {"text": "Hi.", "outputs": []},
        '{"text": "Hi.", "fps": 1e999, "outputs": ["out/l.mp4"]}',
    ])
    with pytest.raises(OlgaError) as info:
        joblist.read(path)
    text = str(info.value)
    src = str(path)
    assert "16 errors in the job list; nothing was run" in text
    expected = [
        (2, "not valid JSON"),
        (3, "outputs: missing"),
        (4, "NaN is not a JSON number"),
        (5, '"colour": unknown key'),
        (6, 'rate: expected a whole number of words per minute, got a string "fast"'),
        (7, "pitch: 500 is outside 0..100"),
        (8, "outputs[0]:"),
        (9, "is also written by line 1"),
        (10, "audio:"),
        (11, "folder"),
        (12, "even width and height"),
        (13, "a job is a JSON object"),
        (14, "the key 'text' is given twice"),
        (15, "text: nothing to say"),
        (16, "outputs: empty"),
        (17, "fps: expected a finite number"),
    ]
    for line, what in expected:
        assert any(row.strip().startswith(f"{src}:{line}: ") and what in row
                   for row in text.splitlines()), (line, what, text)
    assert f"{src}:1:" not in text  # the good line is not blamed
    assert "missing.wav: no such file" in text


def test_ssml_errors_name_the_job_file_its_line_the_field_and_the_ssml_line(tmp_path):
    """an SSML job's errors read like the others: ``FILE:LINE: FIELD: ...``; a text file's
    SSML is named with the line inside it; SSML for a voice that reads none (Piper) is refused
    before anything runs (it failed in the worker)"""
    (tmp_path / "out").mkdir()
    (tmp_path / "talk.ssml").write_text('<speak>Hello,\nthere.\n<break time="soon"/></speak>')
    path = write_jobs(tmp_path, [
        {"text": "Fine.", "outputs": ["out/ok.wav"]},
        {"text": "<speak>a <prosody rate='9000%'>b</prosody></speak>", "ssml": True,
         "outputs": ["out/a.wav"]},
        {"text_file": "talk.ssml", "ssml": True, "outputs": ["out/b.wav"]},
        {"text": "<speak>a <break", "ssml": True, "outputs": ["out/c.wav"]},
        {"text": "<speak>Hello</speak>", "ssml": True, "voice": "piper:en_US-joe-medium",
         "outputs": ["out/d.wav"]},
    ])
    with pytest.raises(OlgaError) as info:
        joblist.read(path)
    rows = str(info.value).splitlines()
    src = str(path)
    expected = [
        (2, 'text: SSML line 1: <prosody rate="9000%">: at most 400 either way'),
        (3, f'text_file: {tmp_path / "talk.ssml"}: SSML line 3: <break time="soon">: expected '
            'a duration'),
        (4, "text: SSML line 1, column"),
        (5, "ssml: the Piper backend does not read SSML"),
    ]
    for line, what in expected:
        assert any(row.strip().startswith(f"{src}:{line}: {what}") for row in rows), (line, rows)
    assert "4 errors in the job list" in rows[0] and not any(f"{src}:1:" in r for r in rows)


def test_a_jobs_file_with_a_byte_order_mark_is_read(tmp_path):
    """saved by a Windows editor (UTF-8 with BOM): 'not valid JSON: Unexpected UTF-8 BOM'"""
    (tmp_path / "jobs.jsonl").write_bytes(
        b"\xef\xbb\xbf" + json.dumps({"text": "Hi.", "outputs": ["a.wav"]}).encode() + b"\n")
    [job] = joblist.read(tmp_path / "jobs.jsonl")
    assert job.line == 1 and job.outputs == [str(tmp_path / "a.wav")]


def test_a_bad_job_list_runs_nothing_and_exits_2(tmp_path, capsys):
    (tmp_path / "out").mkdir()
    path = write_jobs(tmp_path, [{"text": "Fine.", "outputs": ["out/ok.wav"]},
                                 {"text": "Hi.", "voice": "no-such-voice-xx", "outputs": ["out/b.wav"]}])
    assert cli.main(["batch", str(path), "--jobs", "1"]) == 2
    err = capsys.readouterr().err
    assert f"{path}:2: voice:" in err and "Traceback" not in err
    assert list((tmp_path / "out").iterdir()) == []
    assert not (tmp_path / "jobs.manifest.jsonl").exists()


def test_jobs_become_olga_say_arguments_with_paths_from_the_jobs_folder(tmp_path):
    (tmp_path / "out").mkdir()
    path = write_jobs(tmp_path, [{"id": "a", "text": "-dash first", "size": "64x48",
                                  "voice": "en-us", "outputs": ["out/a.json", "out/a.glb"]}])
    (job,) = joblist.read(path)
    args = joblist.say_namespace(job.argv)
    assert args.text == "-dash first" and (args.width, args.height) == (64, 48)
    assert args.output == [str(tmp_path / "out/a.json"), str(tmp_path / "out/a.glb")]
    # the glb's .wav companion counts as an output: a second job may not write it
    assert str(tmp_path / "out/a.wav") in job.outputs
    changed = joblist.parse(path.read_text().replace("-dash first", "other"), "x", tmp_path)[0]
    assert changed.fingerprint != job.fingerprint


def test_the_command_line_gives_defaults_that_a_job_overrides(tmp_path):
    (tmp_path / "out").mkdir()
    path = write_jobs(tmp_path, [{"text": "A.", "outputs": ["out/a.wav"]},
                                 {"text": "B.", "rate": 200, "outputs": ["out/b.wav"]}])
    a, b = joblist.read(path, defaults={"rate": 120, "voice": "en-us"})
    assert joblist.say_namespace(a.argv).rate == 120
    assert joblist.say_namespace(b.argv).rate == 200
    assert joblist.say_namespace(b.argv).voice == "en-us"


# -- running ----------------------------------------------------------------------------------

def check_take(folder: Path, name: str) -> None:
    """The WAV, the timing JSON and the MP4 of one job agree with each other."""
    import av

    n, rate = wav_samples(folder / f"{name}.wav")
    timing = json.loads((folder / f"{name}.json").read_text())
    assert timing["sample_rate"] == rate
    assert round(timing["phonemes"][-1]["end"] * rate) == n  # the JSON ends on the WAV's end
    with av.open(str(folder / f"{name}.mp4")) as f:
        video, audio = f.streams.video[0], f.streams.audio[0]
        assert (video.codec_context.width, video.codec_context.height) == (64, 48)
        assert audio.rate == rate
        frames = sum(1 for _ in f.decode(video))
    assert frames >= int(n / rate * SMALL["fps"])  # at least as long as the sound


@pytest.mark.gl
def test_three_jobs_on_two_workers_make_every_file_and_a_second_run_skips_them(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    jobs = [{"id": f"j{i}", "text": text, **SMALL,
             "outputs": [f"out/j{i}.wav", f"out/j{i}.json", f"out/j{i}.mp4"]}
            for i, text in enumerate(["Hello.", "A papa.", "Good bye."])]
    path = write_jobs(tmp_path, jobs)
    r = olga_batch(path, "--jobs", 2, "--report", tmp_path / "report.json")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "3 done, 0 already done, 0 failed of 3 jobs" in r.stdout
    for i in range(3):
        check_take(out, f"j{i}")
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["counts"] == {"ok": 3, "skipped": 0, "failed": 0, "not run": 0}
    workers = {j["worker"] for j in report["jobs"]}
    assert len(workers) == 2  # both workers took a job
    # a worker that ran two jobs loaded the character and made its view once
    for j in report["jobs"]:
        assert j["studio"]["characters"] == 1 and j["studio"]["views"] == 1
    assert leftovers(tmp_path) == []

    mtimes = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    r = olga_batch(path, "--jobs", 2)
    assert r.returncode == 0 and "0 done, 3 already done" in r.stdout, r.stdout + r.stderr
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == mtimes

    # a changed job and a deleted output run again; the rest stays as it is
    jobs[1]["text"] = "A mama."
    write_jobs(tmp_path, jobs)
    (out / "j2.json").unlink()
    r = olga_batch(path, "--jobs", 2)
    assert r.returncode == 0 and "2 done, 1 already done" in r.stdout, r.stdout + r.stderr
    now = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    assert all(now[f"j0.{x}"] == mtimes[f"j0.{x}"] for x in ("wav", "json", "mp4"))
    assert all(now[f"j1.{x}"] != mtimes[f"j1.{x}"] for x in ("wav", "json", "mp4"))
    check_take(out, "j1")
    check_take(out, "j2")

    r = olga_batch(path, "--jobs", 1, "--force", "--check")
    assert r.returncode == 0 and "3 jobs are fine; 0 already done, 3 to run" in r.stdout


def test_the_cost_of_a_job_grows_with_its_text_its_rate_and_its_video(tmp_path):
    (tmp_path / "out").mkdir()
    words = "A papa and a mama bought a lamp in Bombay. "
    path = write_jobs(tmp_path, [
        {"id": "short", "text": "Hi.", "outputs": ["out/a.wav"]},
        {"id": "long", "text": words * 4, "outputs": ["out/b.wav"]},
        {"id": "fast", "text": words * 4, "rate": 350, "outputs": ["out/c.wav"]},
        {"id": "video", "text": words * 4, "size": "320x240", "outputs": ["out/d.mp4"]},
        {"id": "big", "text": words * 4, "width": 640, "height": 480, "outputs": ["out/e.mp4"]},
    ])
    cost = {job.id: job.cost for job in joblist.read(path)}
    assert 0 < cost["short"] < cost["fast"] < cost["long"] < cost["video"] < cost["big"]
    assert cost["fast"] == pytest.approx(cost["long"] / 2)
    assert cost["big"] - cost["long"] == pytest.approx(4 * (cost["video"] - cost["long"]))


@pytest.mark.gl
def test_the_longest_jobs_are_handed_out_first_and_reported_in_their_order(tmp_path):
    """So that the last job, run while the other workers have nothing left, is a short one."""
    (tmp_path / "out").mkdir()
    words = "A papa and a mama bought a lamp in Bombay. "
    jobs = [{"id": "short", "text": "Hi.", "outputs": ["out/a.wav"]},
            {"id": "video", "text": "A papa.", **SMALL, "outputs": ["out/b.mp4"]},
            {"id": "long", "text": words * 3, "outputs": ["out/c.wav", "out/c.json"]}]
    path = write_jobs(tmp_path, jobs)
    cost = {job.id: job.cost for job in joblist.read(path)}
    r = olga_batch(path, "--jobs", 1, "--report", tmp_path / "report.json")
    assert r.returncode == 0, r.stdout + r.stderr
    report = json.loads((tmp_path / "report.json").read_text())
    assert [j["id"] for j in report["jobs"]] == ["short", "video", "long"]  # by line
    started = [j["id"] for j in sorted(report["jobs"], key=lambda j: j["started_at"])]
    assert started == sorted(cost, key=lambda k: -cost[k])
    for j in report["jobs"]:
        assert j["seconds"] > 0 and 0 < j["cpu_s"]
        assert abs(j["started_at"] - time.time()) < 600


@pytest.mark.gl
@pytest.mark.parametrize("engine", ["local", "dask"])
def test_a_script_without_a_main_guard_runs_its_batch(tmp_path, engine):
    """a user's script calling the batch at its top level (no ``if __name__ == "__main__":``):
    the spawned workers re-ran the script, which started the batch again in each of them, and
    every job failed ("the worker process ended (exit status 1)", a traceback per worker)"""
    if engine == "dask":
        pytest.importorskip("distributed", reason="olga[dask] is part of make setup")
    write_jobs(tmp_path, [{"text": "Hello there.", "outputs": ["a.wav"]},
                          {"text": "A papa.", "outputs": ["b.wav"]}])
    script = tmp_path / "make_takes.py"
    script.write_text(
        "from olga.batch import jobs, pool\n"
        "from olga.batch.run import run_batch\n"
        "from olga import cli\n"
        "print('the script ran')\n"
        + ("s = run_batch(jobs.read('jobs.jsonl'), pool.LocalPool(2), 'jobs.manifest.jsonl', "
           "jobs_file='jobs.jsonl')\nprint('exit', s.exit_status())\n" if engine == "local" else
           "print('exit', cli.main(['batch', 'jobs.jsonl', '--jobs', '2', '--engine', 'dask', "
           "'--no-progress']))\n"))
    env = {**os.environ, "EGL_PLATFORM": "surfaceless"}
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                          text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.count("the script ran") == 1 and "exit 0" in done.stdout, done.stdout
    assert "Traceback" not in done.stderr and "2 done, 0 already done, 0 failed" in done.stdout
    assert wav_samples(tmp_path / "a.wav")[0] > 1000 and wav_samples(tmp_path / "b.wav")[0] > 1000


def test_a_failing_job_is_reported_while_the_others_finish(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (tmp_path / "broken.glb").write_bytes(b"glTF this is not a character")
    path = write_jobs(tmp_path, [
        {"id": "good1", "text": "One.", "outputs": ["out/1.wav", "out/1.rhubarb.tsv"]},
        {"id": "bad", "text": "Two.", "character": "broken.glb", **SMALL,
         "outputs": ["out/2.mp4"]},
        {"id": "good3", "text": "Three.", **SMALL, "outputs": ["out/3.mp4"]},
    ])
    r = olga_batch(path, "--jobs", 2, "--report", tmp_path / "report.json")
    assert r.returncode == 1, r.stdout + r.stderr
    assert "2 done, 0 already done, 1 failed of 3 jobs" in r.stdout
    assert f"{path}:2: bad: " in r.stdout and "broken.glb" in r.stdout
    assert "Traceback" not in r.stdout + r.stderr
    assert sorted(p.name for p in out.iterdir()) == ["1.rhubarb.tsv", "1.wav", "3.mp4"]
    report = json.loads((tmp_path / "report.json").read_text())
    bad = [j for j in report["jobs"] if j["status"] == "failed"]
    assert [j["id"] for j in bad] == ["bad"] and "broken.glb" in bad[0]["error"]
    assert report["exit_status"] == 1
    # the failed job is tried again next time; the finished ones are not
    r = olga_batch(path, "--jobs", 2)
    assert r.returncode == 1 and "0 done, 2 already done, 1 failed" in r.stdout


@pytest.mark.gl
@pytest.mark.parametrize("how", ["ctrl-c", "sigterm"])
def test_a_batch_stopped_midway_leaves_no_partial_file_and_resumes(tmp_path, how):
    out = tmp_path / "out"
    out.mkdir()
    jobs = [{"id": f"j{i}", "text": "A papa and a mama.", **SMALL,
             "outputs": [f"out/j{i}.wav", f"out/j{i}.mp4"]} for i in range(4)]
    path = write_jobs(tmp_path, jobs)
    env = {**os.environ, "EGL_PLATFORM": "surfaceless"}
    proc = subprocess.Popen([sys.executable, "-m", "olga.cli", "batch", str(path), "--jobs", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=True)
    try:
        # wait until a video is being written (its temporary file is there), then stop
        deadline = time.monotonic() + 300
        while not any(n.endswith(".mp4") and n.startswith(".") for n in leftovers(out)):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "no video was started"
            time.sleep(0.05)
        if how == "ctrl-c":  # the terminal sends SIGINT to the whole process group
            os.killpg(proc.pid, signal.SIGINT)
        else:
            proc.send_signal(signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, stdout + stderr
    assert "batch interrupted" in stdout and "Traceback" not in stdout + stderr
    assert leftovers(out) == []  # no temporary file left behind
    finished = {p.stem for p in out.glob("*.mp4")}
    assert len(finished) < 4
    for name in finished:  # what is there is complete
        check_mp4_plays(out / f"{name}.mp4")
    done_before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    manifest = [json.loads(x) for x in (tmp_path / "jobs.manifest.jsonl").read_text().splitlines()]
    recorded = {m["id"] for m in manifest}
    # the rerun does the rest and leaves what was recorded alone
    r = olga_batch(path, "--jobs", 2)
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"{len(recorded)} already done" in r.stdout
    for m in manifest:
        for p in m["outputs"]:
            assert Path(p).stat().st_mtime_ns == done_before[Path(p).name]
    assert sorted(p.name for p in out.glob("*.mp4")) == [f"j{i}.mp4" for i in range(4)]
    assert leftovers(out) == []


def check_mp4_plays(path: Path) -> None:
    import av

    with av.open(str(path)) as f:
        assert sum(1 for _ in f.decode(f.streams.video[0])) > 10


def test_a_missing_dask_gives_the_install_hint(tmp_path):
    (tmp_path / "out").mkdir()
    path = write_jobs(tmp_path, [{"text": "Hi.", "outputs": ["out/a.wav"]}])
    code = ("import sys\n"
            "class Block:\n"
            "    def find_spec(self, name, path=None, target=None):\n"
            "        if name == 'dask' or name.startswith('dask.') or name == 'distributed':\n"
            "            raise ImportError('No module named ' + repr(name))\n"
            "sys.meta_path.insert(0, Block())\n"
            "from olga import cli\n"
            f"sys.exit(cli.main(['batch', {str(path)!r}, '--engine', 'dask']))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert "pip install 'olga[dask]'" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "out" / "a.wav").exists()


@pytest.mark.gl
@pytest.mark.slow
def test_the_same_jobs_on_a_dask_local_cluster(tmp_path):
    pytest.importorskip("dask.distributed", reason="pip install 'olga[dask]'")
    out = tmp_path / "out"
    out.mkdir()
    jobs = [{"id": f"d{i}", "text": text, **SMALL,
             "outputs": [f"out/d{i}.wav", f"out/d{i}.json", f"out/d{i}.mp4"]}
            for i, text in enumerate(["Hello.", "A papa.", "Good bye."])]
    path = write_jobs(tmp_path, jobs)
    r = olga_batch(path, "--engine", "dask", "--jobs", 2, "--report", tmp_path / "report.json")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "a Dask LocalCluster of 2 processes" in r.stdout
    for i in range(3):
        check_take(out, f"d{i}")
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["engine"] == "dask" and report["counts"]["ok"] == 3
    assert len({j["worker"] for j in report["jobs"]}) == 2
    # the manifest is the client's: the local pool resumes a Dask run
    r = olga_batch(path, "--jobs", 1)
    assert r.returncode == 0 and "0 done, 3 already done" in r.stdout


# -- the studio: a worker's view, renderer and characters kept between exports ---------------

@pytest.mark.gl
def test_exports_in_a_studio_reuse_its_view_and_give_the_same_pixels(tmp_path, gl):
    import av

    from olga import paths, speech, video
    from olga.video.studio import Studio

    utterance = speech.synthesize("Hi papa.")
    tracks = speech.tracks(utterance)
    character = str(paths.default_character())

    def frames(path):
        with av.open(str(path)) as f:
            return np.stack([fr.to_ndarray(format="rgb24") for fr in f.decode(f.streams.video[0])])

    alone = video.export_mp4(path=tmp_path / "alone.mp4", utterance=utterance, tracks=tracks,
                             character=character, width=64, height=48, fps=20)
    studio = Studio()
    try:
        with studio:
            for i in range(2):
                video.export_mp4(path=tmp_path / f"s{i}.mp4", utterance=utterance,
                                 tracks=tracks, character=character, width=64, height=48, fps=20)
            video.export_mp4(path=tmp_path / "big.mp4", utterance=utterance, tracks=tracks,
                             character=character, width=96, height=72, fps=20)
        assert studio.made == {"characters": 1, "views": 1, "renderers": 1}
    finally:
        studio.release()
    gl.make_current()
    a, s0, s1 = frames(tmp_path / "alone.mp4"), frames(tmp_path / "s0.mp4"), frames(tmp_path / "s1.mp4")
    assert a.shape[0] == alone.frames and a.shape == s0.shape == s1.shape
    assert np.array_equal(s0, s1)
    assert np.array_equal(a, s0)  # the same pixels as an export made alone
    assert frames(tmp_path / "big.mp4").shape[1:3] == (72, 96)


def worker_pids(parent: int) -> list[int]:
    """The batch's worker processes (its spawned children, not multiprocessing's resource
    tracker), from /proc."""
    pids = []
    for task in Path(f"/proc/{parent}/task").iterdir():
        for pid in (task / "children").read_text().split():
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ")
            if b"multiprocessing" in cmd and b"resource_tracker" not in cmd:
                pids.append(int(pid))
    return pids


@pytest.mark.gl
@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs Linux /proc")
def test_a_worker_killed_fails_its_job_and_another_worker_takes_over(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    jobs = [{"id": f"k{i}", "text": "A papa and a mama.", **SMALL,
             "outputs": [f"out/k{i}.mp4"]} for i in range(3)]
    path = write_jobs(tmp_path, jobs)
    env = {**os.environ, "EGL_PLATFORM": "surfaceless"}
    proc = subprocess.Popen([sys.executable, "-m", "olga.cli", "batch", str(path), "--jobs", "1",
                             "--report", str(tmp_path / "report.json")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        deadline = time.monotonic() + 300
        while not any(n.startswith(".k0.mp4") for n in leftovers(out)):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "no video was started"
            time.sleep(0.05)
        (victim,) = worker_pids(proc.pid)
        os.kill(victim, signal.SIGKILL)  # what the out-of-memory killer does
        stdout, stderr = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1, stdout + stderr
    assert "2 done, 0 already done, 1 failed" in stdout
    assert "k0: the worker process was killed by SIGKILL" in stdout
    assert "temporary file removed" in stdout  # what the killed worker was writing
    assert leftovers(out) == []
    assert sorted(p.name for p in out.glob("*.mp4")) == ["k1.mp4", "k2.mp4"]
    report = json.loads((tmp_path / "report.json").read_text())
    assert len({j["worker"] for j in report["jobs"]}) == 2  # a new worker took over


def test_the_progress_bar_is_drawn_on_a_terminal_only(tmp_path):
    import pty

    (tmp_path / "out").mkdir()
    path = write_jobs(tmp_path, [{"text": "One.", "outputs": ["out/1.wav"]},
                                 {"text": "Two.", "outputs": ["out/2.rhubarb.tsv"]}])
    r = olga_batch(path, "--jobs", 1)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "\r" not in r.stderr and "batch [" not in r.stderr + r.stdout

    master, slave = pty.openpty()
    env = {**os.environ, "EGL_PLATFORM": "surfaceless"}
    proc = subprocess.Popen([sys.executable, "-m", "olga.cli", "batch", str(path), "--jobs", "1",
                             "--force"], stdout=subprocess.PIPE, stderr=slave, env=env, text=True)
    os.close(slave)
    seen = b""
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the terminal closed: the batch has ended
            break
        if not chunk:
            break
        seen += chunk
    os.close(master)
    stdout, _ = proc.communicate(timeout=120)
    assert proc.returncode == 0, stdout
    assert b"batch [" in seen and b"2/2 jobs" in seen and b"\r" in seen
    assert "2 done" in stdout


@pytest.mark.gl
@pytest.mark.slow
def test_a_job_over_the_timeout_is_stopped_cleanly_and_the_next_one_runs(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    long_text = " ".join(["A papa and a mama went to the market to buy some bread."] * 12)
    path = write_jobs(tmp_path, [
        {"id": "long", "text": long_text, "rate": 80, **SMALL, "fps": 120,
         "outputs": ["out/long.mp4"]},
        {"id": "short", "text": "Short.", "outputs": ["out/short.wav"]},
    ])
    r = olga_batch(path, "--jobs", 1, "--timeout", 20)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "long: timed out after 20 s (stopped)" in r.stdout
    assert "1 done, 0 already done, 1 failed" in r.stdout
    assert sorted(p.name for p in out.iterdir()) == ["short.wav"]  # nothing of the long one


def test_the_manifest_skips_a_line_cut_short_and_two_batches_cannot_share_it(tmp_path):
    from olga.batch.manifest import Manifest, output_state

    (tmp_path / "out").mkdir()
    path = write_jobs(tmp_path, [{"text": "One.", "outputs": ["out/1.wav"]},
                                 {"text": "Two.", "outputs": ["out/2.wav"]}])
    one, two = joblist.read(path)
    for job in (one, two):
        Path(job.outputs[0]).write_bytes(b"RIFF")
    m_path = tmp_path / "jobs.manifest.jsonl"
    with Manifest(m_path) as manifest:
        assert not manifest.finished(one)  # the file is there, but no record says it is done
        manifest.record(one, output_state(one.outputs), 1.0)
        with pytest.raises(OlgaError, match="another olga batch is running"):
            Manifest(m_path).__enter__()
    with open(m_path, "a") as f:  # a kill while the second line was written
        f.write('{"fingerprint": "' + two.fingerprint + '", "outp')
    with Manifest(m_path) as manifest:
        assert manifest.finished(one) and not manifest.finished(two)
        manifest.record(two, output_state(two.outputs), 1.0)
    with Manifest(m_path) as manifest:
        assert manifest.finished(one) and manifest.finished(two)
    os.utime(one.outputs[0], ns=(1, 1))  # replaced since: made again
    with Manifest(m_path) as manifest:
        assert not manifest.finished(one)


def free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.gl
@pytest.mark.slow
def test_a_dask_cluster_started_as_docs_batch_md_says_runs_the_jobs(tmp_path):
    """``dask scheduler`` and ``dask worker --nworkers 2 --nthreads 1`` as separate programs
    (on 127.0.0.1 here), the batch pointed at them with ``--scheduler``."""
    pytest.importorskip("dask.distributed", reason="pip install 'olga[dask]'")
    dask = Path(sys.executable).with_name("dask")
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "EGL_PLATFORM": "surfaceless"}
    logs = tmp_path / "logs"
    logs.mkdir()
    out = tmp_path / "out"
    out.mkdir()
    procs = []
    try:
        procs.append(subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port",
                                       str(port), "--no-dashboard"], env=env,
                                      stdout=open(logs / "s.log", "w"), stderr=subprocess.STDOUT))
        procs.append(subprocess.Popen([str(dask), "worker", address, "--nworkers", "2",
                                       "--nthreads", "1", "--no-dashboard", "--host",
                                       "127.0.0.1"], env=env, stdout=open(logs / "w.log", "w"),
                                      stderr=subprocess.STDOUT))
        path = write_jobs(tmp_path, [{"id": f"r{i}", "text": text, **SMALL,
                                      "outputs": [f"out/r{i}.wav", f"out/r{i}.json",
                                                  f"out/r{i}.mp4"]}
                                     for i, text in enumerate(["Hello.", "A papa."])])
        r = olga_batch(path, "--engine", "dask", "--scheduler", address,
                       "--report", tmp_path / "report.json")
        assert r.returncode == 0, r.stdout + r.stderr + (logs / "w.log").read_text()[-2000:]
        assert f"on Dask scheduler {address}" in r.stdout
        for i in range(2):
            check_take(out, f"r{i}")
        report = json.loads((tmp_path / "report.json").read_text())
        assert report["engine"] == "dask" and report["counts"]["ok"] == 2
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(30)
            except subprocess.TimeoutExpired:
                p.kill()
    r = olga_batch(path, "--engine", "dask", "--scheduler", address)  # all done: no connection
    assert r.returncode == 0 and "0 done, 2 already done" in r.stdout


def test_an_unreachable_dask_scheduler_is_one_clear_error(tmp_path):
    pytest.importorskip("dask.distributed", reason="pip install 'olga[dask]'")
    (tmp_path / "out").mkdir()
    path = write_jobs(tmp_path, [{"text": "Hi.", "outputs": ["out/a.wav"]}])
    r = olga_batch(path, "--engine", "dask", "--scheduler", "nonsense://x")
    assert r.returncode == 2 and "--scheduler nonsense://x: unknown address scheme" in r.stderr
    assert "Traceback" not in r.stderr
    r = olga_batch(path, "--scheduler", "tcp://127.0.0.1:1")
    assert r.returncode == 2 and "give --engine dask too" in r.stderr


def test_temporary_files_of_a_killed_run_are_removed_when_their_job_runs_again(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    path = write_jobs(tmp_path, [{"text": "Hi.", "outputs": ["out/a.wav", "out/a.json"]}])
    stale, live = out / ".a.wav.k3j9x0qz.tmp", out / ".a.json.p0o9i8u7.tmp"
    stale.write_bytes(b"RIFF half")
    live.write_bytes(b"{")
    old = time.time() - 3600
    os.utime(stale, (old, old))  # an hour old: its writer is gone; the other one may be alive
    r = olga_batch(path, "--jobs", 1)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "removed 1 temporary file of an earlier run that was killed" in r.stdout
    assert not stale.exists() and live.exists()
    assert (out / "a.wav").exists() and (out / "a.json").exists()
