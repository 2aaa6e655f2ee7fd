"""The editor kill test: a real editor process (``olga edit``) is killed with SIGKILL at random
moments (seeded) while it edits, pauses and saves; after each kill the file on disk is a valid
character and the recovery file holds every edit older than the autosave interval.

Each run continues from what the last one left (``--recover``), as a user would after a crash.
Most runs are headless (``--headless --script``, the script waiting in the event loop); a few
run the window under the X server the suite runs in.  The editor logs each edit it finishes
(its number and the time) to a file; the test compares the log with what the recovery file (or,
after a save, the file) holds.  It prints the edits lost: those younger than the autosave
interval may be lost (they were not yet written), older ones may not.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

from editor.files import recovery_files
from olga import charfile

ROOT = Path(__file__).resolve().parents[1]
#: the autosave timing of the test's editors: a write 0.5 s after the last edit and, while
#: edits keep coming, at least every second (the defaults are 2 s and 5 s)
DELAY, INTERVAL = 0.5, 1.0
SEED = 20261216
#: files edited side by side, editors (each killed) per file, of them with the window
CHAINS, RUNS, WINDOW_RUNS = 2, 11, (2, 1)
#: how many runs of each file are killed during a save (just after it starts writing)
SAVE_KILLS = (3, 3)

#: the editor's script: edits at the pace the test chose (continuous: every 0.3 s; paused:
#: bursts with 1.5 s pauses), a save now and then, each finished edit logged with its time
DRIVE = r"""
set ::log [open $::env(OLGA_KILL_LOG) a]
fconfigure $::log -buffering line
set ::n 0
proc Edit {} {
    global n mode cycle
    incr n
    set name c${cycle}_$n
    olga::edit::param create $name -group face
    if {$n % 4 == 0} {
        olga::edit::select vertices [list [expr {$n * 37 % 5000}] [expr {$n * 53 % 5000}]]
        olga::edit::deformator add translation
        olga::edit::weights set 0.5
    }
    puts $::log "edit $name [clock milliseconds]"
    if {$n % 9 == 0} {
        puts $::log "save-begin $n [clock milliseconds]"
        olga::edit::save
        puts $::log "save-end $n [clock milliseconds]"
    }
    set wait 300
    if {$mode eq "paused" && $n % 4 == 0} { set wait 1500 }
    after $wait Edit
}
after 50 Edit
if {![info exists ::tk_version]} { vwait ::forever }
"""


def _editor(path: Path, script: Path, log: Path, cycle: int, mode: str, window: bool):
    env = dict(os.environ, OLGA_KILL_LOG=str(log))
    tcl = script.with_name(f"drive_{cycle}.tcl")
    tcl.write_text(f"set ::cycle {cycle}\nset ::mode {mode}\n" + DRIVE, encoding="utf-8")
    cmd = [sys.executable, "-m", "olga.cli", "edit", str(path), "--recover", "--script", str(tcl),
           "--autosave-delay", str(DELAY), "--autosave-interval", str(INTERVAL)]
    if not window:
        cmd.append("--headless")
    return subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, start_new_session=True)


def _edits(log: Path, cycle: int) -> list[tuple[str, float]]:
    out = []
    for line in log.read_text(encoding="utf-8").splitlines():
        words = line.split()
        if len(words) == 3 and words[0] == "edit" and words[1].startswith(f"c{cycle}_"):
            out.append((words[1], int(words[2]) / 1000.0))
    return out


def _state(path: Path):
    """What a restart would restore: the newest recovery file, else the file itself."""
    leftovers = [r for r in recovery_files(path) if not r.alive]
    source = leftovers[0].path if leftovers else path
    return charfile.load(source), source


def _chain(tmp_path: Path, chain: int, plan: list[bool], at_save: set[int]) -> dict:
    """One file edited by a run of editors, each killed: ``plan`` says which run has the
    window.  Returns the figures and a line per kill."""
    rng = random.Random(SEED + chain)
    folder = tmp_path / f"chain{chain}"
    folder.mkdir()
    path = folder / "head.glb"
    path.write_bytes((ROOT / "characters" / "testhead.glb").read_bytes())
    log = folder / "edits.log"
    log.touch()
    out = {"report": [], "lost_old": [], "lost": 0, "during_save": 0, "made": 0, "path": path}
    for cycle, in_window in enumerate(plan):
        mode = rng.choice(["continuous", "paused"])
        proc = _editor(path, folder / "drive.tcl", log, cycle, mode, in_window)
        try:
            # wait for its first edit, then let it work for a random time
            deadline = time.monotonic() + 90
            while not _edits(log, cycle):
                assert proc.poll() is None, proc.stderr.read().decode()
                assert time.monotonic() < deadline, "the editor made no edit in 90 s"
                time.sleep(0.02)
            if cycle in at_save:  # kill it while it writes the file
                seen = log.read_text(encoding="utf-8").count("save-begin")
                while log.read_text(encoding="utf-8").count("save-begin") == seen:
                    assert time.monotonic() < deadline, "the editor did not save"
                    time.sleep(0.003)
                time.sleep(rng.uniform(0.0, 0.03))
            else:
                time.sleep(rng.uniform(0.3, 2.5))
        finally:
            killed = time.time()
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10)
            err = proc.stderr.read().decode(errors="replace")
            proc.stderr.close()
        if log.read_text(encoding="utf-8").rstrip().splitlines()[-1].startswith("save-begin"):
            out["during_save"] += 1
        # the file on disk is a valid character, and so is the recovery file
        charfile.load(path)
        state, source = _state(path)
        have = set(state.parameter_names)
        edits = _edits(log, cycle)
        out["made"] += len(edits)
        lost = [(name, killed - t) for name, t in edits if name not in have]
        old = [name for name, age in lost if age > INTERVAL]
        out["lost"] += len(lost)
        where = f"{chain}.{cycle:02d} ({'window' if in_window else 'headless'}, {mode})"
        out["report"].append(f"kill {where}: {len(edits)} edits, lost {len(lost)} (all younger "
                             f"than {INTERVAL:g} s: {not old}), restored from {source.name}")
        if old:
            out["lost_old"].append(f"kill {where}: edits older than {INTERVAL} s lost: {old}; "
                                   f"ages {[(n, round(a, 2)) for n, a in lost]}; restored from "
                                   f"{source.name}; stderr: {err[-2000:]}")
    out["have"] = have
    return out


def test_killing_the_editor_at_random_moments_loses_no_edit_older_than_the_interval(tmp_path):
    """Two files, each edited by a run of 11 editors (two chains at a time: the editors take
    seconds to start on a busy machine), every editor killed."""
    from concurrent.futures import ThreadPoolExecutor

    rng = random.Random(SEED)
    window = bool(os.environ.get("DISPLAY"))
    plans, saves = [], []
    for chain in range(CHAINS):
        plan = [False] * (RUNS - WINDOW_RUNS[chain]) + [True] * (WINDOW_RUNS[chain] if window else 0)
        rng.shuffle(plan)
        plans.append(plan)
        saves.append(set(rng.sample(range(len(plan)), SAVE_KILLS[chain])))
    t_start = time.monotonic()
    with ThreadPoolExecutor(CHAINS) as pool:
        results = list(pool.map(lambda c: _chain(tmp_path, c, plans[c], saves[c]), range(CHAINS)))
    wall = time.monotonic() - t_start
    kills = sum(len(p) for p in plans)
    print("\n" + "\n".join(line for r in results for line in r["report"]))
    print(f"{kills} kills ({sum(r['during_save'] for r in results)} during a save), "
          f"{sum(r['made'] for r in results)} edits, {sum(r['lost'] for r in results)} lost "
          f"(younger than the {INTERVAL:g} s interval), "
          f"{sum(len(r['lost_old']) for r in results)} older lost; {wall:.0f} s, "
          f"load {os.getloadavg()[0]:.1f}")
    assert kills >= 20
    assert not [x for r in results for x in r["lost_old"]]
    # a last editor opens each file cleanly: no temporary file left, every edit restored
    from editor.model import EditorSession

    for r in results:
        folder = r["path"].parent
        leftovers = [p for p in folder.iterdir() if p.name.endswith(".olga-tmp")]
        e = EditorSession.open(r["path"], recover=True)
        assert not [p for p in leftovers if p.exists()], "stale temporary files were not removed"
        assert set(e.character.parameter_names) >= r["have"]
        e.discard_recovery()


def test_continuous_editing_is_autosaved_every_interval(tmp_path):
    """An edit every 0.1 s for 3 s with a 1 s interval: the recovery file is rewritten as
    edits keep coming (not only after a pause), each edit in it within the interval."""
    from editor.model import EditorSession

    path = tmp_path / "head.glb"
    path.write_bytes((ROOT / "characters" / "testhead.glb").read_bytes())
    e = EditorSession.open(path)
    e.files.configure(delay=2.0, interval=1.0)
    e.files.start_autosave()
    made, written = [], []
    t0 = time.monotonic()
    last = None
    while time.monotonic() - t0 < 3.0:
        e.set_character_info(description=f"edit {len(made)}")
        made.append(time.monotonic())
        time.sleep(0.1)
        rec = e.files.last_recovery
        if rec is not None and rec.stat().st_mtime != last:
            last = rec.stat().st_mtime
            written.append(time.monotonic())
    e.files.stop_autosave()
    assert len(written) >= 2, "continuous editing was never autosaved"
    # every edit made before the last write but the newest is in a file within the interval
    for t in made:
        later = [w for w in written if w >= t]
        if later:
            assert later[0] - t <= 1.0 + 0.15
    assert charfile.load(e.files.last_recovery).metadata["description"].startswith("edit ")
