"""Tcl commands for gestures: arm and gaze poses (inverse kinematics), targets, idle life.

Rows for the one command table, added by :func:`register` (called by ``olga.toolkit``).  The gesture and expression templates
themselves are Tcl procedures in ``tcl/lib/`` built from ``olga::traj``; these commands give
them what Tcl should not compute: where things are, and the joint values that point or look at
them (``olga.anim.ik``).

Targets.  Wherever a command takes a ``target`` it may be

- a direction word: ``left``, ``right`` (the character's), ``up``, ``down``, ``forward``, ``back``;
- ``{azimuth elevation}`` in degrees (azimuth 0 straight ahead, positive to the character's left);
- ``{x y z}``: a point in the scene, millimetres in character space (+Y up, +Z forward, +X the
  character's left);
- a named target (``olga::target``), a landmark of the character (``nose_tip``,
  ``hand_tip_left``, ...), or ``camera`` (also ``viewer``, ``user``): the camera's eye.

Units: millimetres, degrees.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from olga.anim import idle as idle_
from olga.anim import ik
from olga.errors import OlgaError
from olga.maths import unit
from olga.tclbridge import Rows

ROWS = Rows()
command = ROWS.command


def register(table) -> None:
    """Add the gesture rows (targets, arm and gaze poses, idle life, held values) to ``table``."""
    ROWS.register(table)


CAMERA_WORDS = ("camera", "viewer", "user")
#: the eyes' distance to the camera when there is no camera yet (mm)
DEFAULT_VIEWER_DISTANCE = 900.0


@dataclass(frozen=True)
class Target:
    """Where to point or look: a direction ``(3,)`` (unit) or a point ``(3,)`` mm."""

    vector: np.ndarray
    is_point: bool

    def direction_from(self, origin) -> np.ndarray:
        if self.is_point:
            return unit(self.vector - np.asarray(origin, dtype=np.float64))
        return self.vector

    def point_from(self, origin, distance: float = 1000.0) -> np.ndarray:
        if self.is_point:
            return self.vector
        return np.asarray(origin, dtype=np.float64) + self.vector * distance


def targets(session) -> dict[str, tuple[float, float, float]]:
    """The named targets of a session (``olga::target``): ``session.targets``."""
    return session.targets


def resolve(ctx, words: list[str]) -> Target:
    """A :class:`Target` from the Tcl words of a target (see the module docstring)."""
    session = ctx.session
    if len(words) == 1:
        word = words[0]
        if word in ik.DIRECTIONS:
            return Target(np.asarray(ik.DIRECTIONS[word], dtype=np.float64), False)
        named = targets(session)
        if word in named:
            return Target(np.asarray(named[word], dtype=np.float64), True)
        character = ctx.character
        if word in character.landmarks:
            v = session.vertices
            return Target(np.asarray(v[character.landmarks[word]], dtype=np.float64), True)
        if word in CAMERA_WORDS:
            return Target(camera_eye(ctx), True)
        known = sorted(set(ik.DIRECTIONS) | set(named) | set(CAMERA_WORDS))
        raise OlgaError(f'bad target "{word}": must be a direction ({", ".join(known)}), '
                        "{azimuth elevation}, {x y z}, a named target (olga::target) "
                        f"or a landmark of {character.name!r} ({', '.join(sorted(character.landmarks))})")
    from olga.tclbridge import TclArgError, tcl_float

    if len(words) not in (2, 3):
        raise OlgaError(f"bad target: {len(words)} words, expected one word, 2 numbers "
                        "(azimuth elevation) or 3 (x y z)")
    try:
        numbers = [tcl_float(w) for w in words]
    except TclArgError as exc:
        raise OlgaError(f'bad target "{" ".join(words)[:60]}": {exc}') from None
    if len(numbers) == 2:
        return Target(ik.direction(*numbers), False)
    if len(numbers) == 3:
        return Target(np.asarray(numbers, dtype=np.float64), True)
    raise OlgaError(f"bad target: {len(numbers)} numbers, expected 2 (azimuth elevation) or "
                    "3 (x y z)")


def camera_eye(ctx) -> np.ndarray:
    """Where the viewer is: the camera's eye, or in front of the character's eyes."""
    session = ctx.session
    if session.camera is not None:
        eye = session.camera.eye
        return np.asarray(eye() if callable(eye) else eye, dtype=np.float64)
    gaze = ik.cached(ctx.character, "gaze")
    return gaze.origin() + np.array([0.0, 0.0, DEFAULT_VIEWER_DISTANCE])


def _current(ctx) -> dict[str, float]:
    return ctx.session.mixer.values(ctx.session.now())


def choose_arm(ctx, target: Target) -> str:
    """``left`` or ``right``: the arm on the target's side (right when straight ahead), or the
    only arm the character can point with."""
    character = ctx.character
    usable = []
    for side in ik.SIDES:
        try:
            ik.cached(character, "arm", side)
            usable.append(side)
        except ik.IKError:
            pass
    if not usable:
        raise ik.IKError(f"character {character.name!r} has no arm to point with "
                         "(needs hand_tip_left/right and shoulder/elbow parameters)")
    if len(usable) == 1:
        return usable[0]
    arms = {s: ik.cached(character, "arm", s) for s in usable}
    mid = (arms["left"].shoulder + arms["right"].shoulder) / 2
    d = target.direction_from(mid)
    return "left" if d[0] > 0.05 else "right"


# ---------------------------------------------------------------------------- commands


@command("olga::hasparam", "name")
def hasparam(ctx, name: str) -> bool:
    """1 if the character on stage has parameter `name`, else 0 (templates skip the parameters
    a character lacks)."""
    session = ctx.session
    if session is None or session.character is None:
        return False
    return session.character.has_param(name)


@command("olga::locate", "target")
def locate(ctx, target: list[str]) -> list:
    """The point `{x y z}` (mm) of a target: a scene point, a named target, a landmark, the
    camera, or a direction (given as the point 1 m from between the eyes along it)."""
    t = resolve(ctx, target)
    gaze = ik.cached(ctx.character, "gaze")
    return [float(c) for c in t.point_from(gaze.origin(_current(ctx)))]


@command("olga::target", "?name? ?xyz?")
def target(ctx, name: str | None = None, xyz: list[float] | None = None):
    """Name a point of the scene, `{x y z}` in mm, for `point`, `lookat` and `olga::armpose`.

    With a name only: its point; with none: a dict of every named target."""
    named = targets(ctx.session)
    if name is None:
        return {k: list(v) for k, v in named.items()}
    if xyz is None:
        if name not in named:
            raise OlgaError(f'no target named "{name}": olga::target lists them')
        return list(named[name])
    if len(xyz) != 3:
        raise OlgaError(f"a target point is {{x y z}}, got {len(xyz)} numbers")
    if name in ik.DIRECTIONS or name in CAMERA_WORDS:
        raise OlgaError(f'"{name}" is a direction word and cannot name a target')
    named[name] = (float(xyz[0]), float(xyz[1]), float(xyz[2]))
    return list(named[name])


@command("olga::armpose", "left|right|auto target ?-extend fraction?")
def armpose(ctx, choice: str, target: list[str], extend: float = 0.97) -> dict:
    """The arm pose that points at a target: a dict `param value ...` of the arm's shoulder,
    elbow and wrist parameters (computed by inverse kinematics on the character).

    The hand tip goes onto the line from the shoulder to the target, `-extend` times the arm's
    length from the shoulder (never past a target point), with the hand lined up with it.
    `auto` takes the arm on the target's side.  Joint limits are respected."""
    if not 0.2 <= extend <= 1.0:
        raise OlgaError(f"-extend must be within 0.2..1, got {extend:g}")
    t = resolve(ctx, target)
    side = choice if choice != "auto" else choose_arm(ctx, t)
    arm = ik.cached(ctx.character, "arm", side)
    d = t.direction_from(arm.shoulder)
    reach = arm.length * extend
    if t.is_point:
        reach = min(reach, 0.97 * float(np.linalg.norm(t.vector - arm.shoulder)))
    key = (tuple(np.round(d, 4)), round(reach, 1))
    cache = arm.__dict__.setdefault("_poses", {})
    if key not in cache:
        if len(cache) > 256:
            cache.clear()
        cache[key] = arm.pose(d, reach=reach)
    return dict(cache[key])


@command("olga::gazepose", "target ?-head share?")
def gazepose(ctx, target: list[str], head: float = 0.6) -> dict:
    """The gaze and head pose that looks at a target: a dict of `gaze_yaw gaze_pitch neck_yaw
    neck_pitch` (those the character has), in degrees.

    The head turns `-head` (0..1, default 0.6) of the way, the eyes the rest; a character
    without turning eyes looks with the head alone."""
    if not 0.0 <= head <= 1.0:
        raise OlgaError(f"-head must be within 0..1, got {head:g}")
    t = resolve(ctx, target)
    gaze = ik.cached(ctx.character, "gaze")
    current = _current(ctx)
    origin = gaze.origin({n: v for n, v in current.items() if n not in gaze.available})
    return gaze.pose(t.point_from(origin), head=head, base=current)


@command("olga::idle", "?state? ?-seed n?")
def idle(ctx, state: str | None = None, seed: int | None = None) -> bool:
    """Switch idle life `on` or `off`; returns 1 if it is on.

    `auto` (what the olga package does at start): on in a live session (the window, `olga run`
    in real time), off on an offline clock (`olga render`, video export, `olga run --fps`), so
    that offline pictures show exactly what the script does; a script that wants idle life in
    its video says `olga::idle on`.

    Idle life: blinks at irregular intervals (2 to 6 s apart), small head and eye movements,
    breathing.  It mixes below everything else (layer `idle`) and is not scheduled work:
    `olga::busy` ignores it, so scripts end when their own animation does.  `-seed` repeats
    one idle life exactly (for videos and tests)."""
    session = ctx.session
    if session is None:
        raise OlgaError("no session: this interpreter only documents the commands")
    if state is not None and state not in ("on", "off", "auto"):
        raise OlgaError(f'bad state "{state}": must be on, off, or auto')
    ctl = idle_.attach(session, enabled=False)
    if state == "auto":
        from olga.anim.clock import ManualClock

        state = "off" if isinstance(session.clock, ManualClock) else "on"
    if state == "on" or (state is None and seed is not None):
        ctl.on(seed)
    elif state == "off":
        ctl.off()
    return ctl.enabled


@command("olga::held", "name")
def held(ctx, name: str) -> float:
    """The value a parameter comes to rest at: where its set trajectories end (the one that
    wins the mix), else its held value; without the offsets added on top (idle life, additive
    gestures, expressions).  Gestures bring joints back there, so a gesture that interrupts
    another still ends where the first would have."""
    ctx.require()
    return rest_value(ctx.session.mixer, name)


def rest_value(mixer, name: str) -> float:
    """See :func:`held`."""
    from olga.anim.mixer import FADE, SET

    p = mixer.param(name)
    playing = [c for c in mixer.channels(name) if c.mode == SET and c.kind == "trajectory"
               and c.on_end != FADE]
    if playing:
        top = max(playing, key=lambda c: (c.layer.rank(name), c.id))
        return p.clamp(top.value(top.t_end))
    return p.clamp(mixer.base[name])
