"""The pose stage of the frame loops (olga.anim.frameloop): pipelined (the next frame posed on
a thread of its own while this one is drawn) it gives the vertices, normals and pixels of the
serial loop for the same times; a pose made for a state that changed is dropped; the window's
loop (Animator) poses each frame for the time it will be shown."""

from __future__ import annotations

import itertools
import time

import numpy as np
import pytest

from olga.anim.clock import ManualClock
from olga.anim.frameloop import PosePipeline
from olga.app.animator import Animator
from olga.render import bench
from olga.render.camera import Camera
from olga.session import Session

TIMES = [k / 60.0 for k in range(12)]


@pytest.fixture(scope="module")
def olga():
    from olga import charfile
    from olga.paths import CHARACTERS

    path = CHARACTERS / "olga.glb"
    if not path.exists():
        pytest.skip("characters/olga.glb not built")
    return charfile.load(path)


def loop(character, pipelined: bool, times=TIMES, motion=bench.moving_values):
    with PosePipeline(pipelined=pipelined) as poses:
        out = list(poses.frames(character, lambda t: motion(character, t), times))
        return out, poses.used


def test_pipelined_poses_are_the_serial_ones(olga):
    """every parameter moving, then the speaking case (the normal solver's partial path):
    the same vertices and normals bit for bit, the next frame made ahead each time"""
    for motion in (bench.moving_values, bench.speaking_values):
        serial, used_serial = loop(olga, False, motion=motion)
        piped, used = loop(olga, True, motion=motion)
        assert used_serial == 0 and used == len(TIMES) - 1
        assert [p.ahead for p in piped] == [False] + [True] * (len(TIMES) - 1)
        assert not any(p.ahead for p in serial)
        for a, b in zip(serial, piped, strict=True):
            assert a.t == b.t and a.values == b.values
            assert np.array_equal(a.vertices, b.vertices)
            assert np.array_equal(a.normals, b.normals)
        # and they are the character's own, as a loop without the pipeline made them
        ref = olga.detached()
        for p in serial:
            v = ref.evaluate(motion(olga, p.t))
            assert np.array_equal(p.vertices, v)
            assert np.array_equal(p.normals, ref.normals(v))
        moved = [not np.array_equal(a.vertices, b.vertices) for a, b in itertools.pairwise(piped)]
        assert all(moved)  # a moving loop, not one pose twelve times


@pytest.mark.gl
@pytest.mark.parametrize("samples", [0, 4])
def test_pipelined_loop_draws_the_pixels_of_the_serial_loop(gl, olga, samples):
    """the offscreen loop of ``olga bench render``, drawn frame by frame both ways: every
    decoded pixel the same"""
    from olga.render.renderer import Renderer

    w, h = 320, 240
    gl.resize(w, h, samples)
    cam = Camera.preset("face", olga, aspect=w / h)
    images = {}
    for pipelined in (False, True):
        r = Renderer(olga)
        try:
            with PosePipeline(pipelined=pipelined) as poses:
                frames = poses.frames(olga, lambda t: bench.moving_values(olga, t), TIMES[:6])
                images[pipelined] = []
                for posed in frames:  # the next pose is under way while this one is drawn
                    r.update(posed.vertices, posed.normals)
                    images[pipelined].append(gl.render(r, cam))
        finally:
            r.release()
    for a, b in zip(images[False], images[True], strict=True):
        assert a.std() > 10  # a real picture
        assert np.array_equal(a, b), int(np.abs(a.astype(int) - b).max())
    assert not np.array_equal(images[True][0], images[True][-1])  # she moved


def test_a_pose_made_for_another_token_is_dropped(olga):
    with PosePipeline() as poses:
        values = bench.moving_values(olga, 0.5)
        poses.ahead(olga, values, 0.5, token="before")
        assert poses.in_flight
        assert poses.take("after") is None  # the state changed: not used
        assert not poses.in_flight and poses.dropped == 1
        now = poses.now(olga, values, 0.5)
        assert not now.ahead
        assert np.array_equal(now.vertices, olga.detached().evaluate(values))


def test_an_error_in_the_pose_thread_reaches_the_caller(olga):
    from olga.errors import ParameterError

    with PosePipeline() as poses:
        poses.ahead(olga, {"no_such_parameter": 1.0}, 0.0, token=1)
        with pytest.raises(ParameterError, match="no_such_parameter"):
            poses.take(1)
        # and the pipeline goes on
        assert poses.now(olga, {}, 0.0).vertices.shape == olga.rest_vertices.shape


class WallClock:
    """Seconds of the wall clock since it was made (the window's clock, readable exactly)."""

    def __init__(self):
        self.origin = time.perf_counter()

    def now(self) -> float:
        return time.perf_counter() - self.origin

    def time_at(self, perf: float) -> float:
        return max(perf, time.perf_counter()) - self.origin


class Scheduler:
    """Tk's ``after`` for the Animator, run by hand: the job due first, once its delay has
    passed; ``started`` and ``due`` are on the session's clock."""

    def __init__(self, clock: WallClock):
        self.clock = clock
        self.jobs: dict[int, tuple[float, object]] = {}
        self.ids = itertools.count(1)
        self.started: list[float] = []  # the clock when each job ran
        self.due: list[float] = []  # and when it was due

    def schedule(self, ms, fn):
        token = next(self.ids)
        self.jobs[token] = (time.perf_counter() + ms / 1000.0, fn)
        return token

    def unschedule(self, token):
        self.jobs.pop(token, None)

    def run_one(self) -> bool:
        if not self.jobs:
            return False
        token = min(self.jobs, key=lambda k: self.jobs[k][0])
        due, fn = self.jobs.pop(token)
        time.sleep(max(0.0, due - time.perf_counter()))
        self.started.append(self.clock.now())
        self.due.append(due - self.clock.origin)
        fn()
        return True


def animate(character, pipelined: bool, poke=None, lead_ms: float = 0.0):
    """The window's loop: a trajectory of the first parameter over 0.5 s; ``poke(session, k)``
    after frame k; the view reports ``shown_after_ms`` = ``lead_ms``.  Returns the frames
    drawn (t, values, vertices, normals), the animator and the scheduler."""
    session = Session(character, clock=ManualClock(0.0))
    session.traj(character.parameters[0].name, [0.5, character.parameters[0].max])  # at 0
    clock = session.clock = WallClock()
    sched = Scheduler(clock)
    drawn = []

    def draw(vertices, values, normals):
        drawn.append((session.time, values, vertices, normals))
        return {"shown_after_ms": lead_ms}

    poses = PosePipeline(pipelined=pipelined)
    animator = Animator(session, draw, sched.schedule, sched.unschedule, poses=poses)
    animator.wake()
    k = 0
    while sched.run_one() and k < 100:
        if poke is not None:
            poke(session, k)
        k += 1
    poses.close()
    return drawn, animator, sched


@pytest.mark.parametrize("pipelined", [False, True])
def test_the_windows_loop_draws_the_pose_of_each_frames_time(olga, pipelined):
    """every frame the window's loop draws is the character posed at that frame's time: the
    mixer's values at t, the vertices deformed by them, their normals (a solver fed the same
    frames); pipelined, nearly every frame was posed ahead, while the one before was drawn"""
    from olga.geometry import NormalSolver

    drawn, animator, _ = animate(olga, pipelined)
    assert len(drawn) >= 8 and not animator.running  # idle once the trajectory ended
    replay = Session(olga, clock=ManualClock(0.0))
    name = olga.parameters[0].name
    replay.traj(name, [0.5, olga.parameters[0].max])
    solver = NormalSolver(olga.triangles, olga.n_vertices)
    times = [t for t, *_ in drawn]
    assert times == sorted(times) and times[-1] >= 0.5
    for t, values, vertices, normals in drawn:
        assert values == replay.mixer.values(t)
        assert np.array_equal(vertices, olga.evaluate(values))
        assert np.array_equal(normals, solver.normals(vertices))
    assert drawn[-1][1][name] == olga.parameters[0].max  # the end of the motion is drawn
    ahead = [st["ahead"] for st in animator.stages]
    if pipelined:
        assert sum(ahead) >= len(drawn) - 2  # all but the first two (after the change)
    else:
        assert sum(ahead) == 0


def test_a_change_between_frames_is_drawn_at_once(olga):
    """a live input (a pose, as ``olga listen --window`` makes every lip frame) drops the
    pose made ahead: the next frame drawn shows it"""
    name = olga.parameters[1].name
    target = olga.parameters[1].max

    def poke(session, k):
        if k == 3:
            session.pose({name: target})

    drawn, animator, _ = animate(olga, True, poke)
    assert len(drawn) >= 8
    assert animator.stages[3]["ahead"] == 1.0  # (the one before the change: made ahead)
    assert drawn[3][1][name] != target and drawn[4][1][name] == target
    assert animator.stages[4]["ahead"] == 0.0  # posed at once, not the stale one
    assert animator.stages[6]["ahead"] == 1.0  # and ahead again once it is quiet


@pytest.mark.parametrize("pipelined", [False, True])
def test_each_frame_is_posed_for_the_time_it_is_shown(olga, pipelined):
    """the view reports 25 ms from hand-over to screen: each frame is posed for its start on
    the clock plus that (pipelined: for the start it is due at, a frame interval on)"""
    drawn, animator, sched = animate(olga, pipelined, lead_ms=25.0)
    times = [t for t, *_ in drawn]
    assert len(sched.started) == len(times) >= 8  # one job a frame
    assert times[0] == pytest.approx(sched.started[0], abs=1e-3)  # no report yet
    # the lead each frame used: the one known after the frame before (the 25 ms and the
    # pose's own time from the frame's start to the hand-over)
    leads = [st["lead_ms"] / 1000.0 for st in animator.stages]
    assert all(lead >= 0.025 for lead in leads)
    for k in range(2, len(times)):
        if pipelined:  # posed at the end of the frame before, for the time it was due at
            # (Tk's `after` takes whole ms: the job runs up to 1 ms before the frame is due;
            # a frame that ended after the next was due poses that one for its end)
            assert (sched.due[k] - 0.0015 <= times[k] - leads[k - 1]
                    <= sched.started[k] + 0.0015), (k, times[k], sched.due[k], leads[k - 1])
        else:  # posed when it started
            assert times[k] == pytest.approx(sched.started[k] + leads[k - 1], abs=0.0005)
