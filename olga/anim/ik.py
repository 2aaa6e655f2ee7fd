"""Inverse kinematics for gestures: arm poses that point, head and eye poses that look.

GL-free and independent of any particular rig: the kinematics are read from the character
itself.  A body joint of an Olga character is a set of parameters whose deformators are
direct-mode rotations (an axis through a pivot, so many degrees per unit of the parameter), and
the character evaluates them from the leaves to the root (fingers, wrist, elbow, shoulder, ...,
neck), so that each joint carries what hangs from it.  :class:`Kinematics` replays exactly those
rotations on a few **probe points** instead of the whole mesh -- the hand tip, the pivots, a
point in front of an eye -- for a whole batch of parameter vectors at once, which is what makes
a numerical Jacobian cheap.  The solvers are damped least squares (Levenberg-Marquardt) inside
the parameters' ranges, so joints never leave their limits.

Non-rotation deformators (a bulging elbow, a scaled cheek) do not move the probes; the tests
check the result against the full ``Character.evaluate``.

Conventions: millimetres in character space, +Y up, the character looks towards +Z, +X is its
left; angles in degrees (radians only inside the maths).  ``values (b, k) float64`` rows are
parameter vectors in the order of ``Kinematics.params``; ``points (b, p, 3) float64``.

Pointing.  The pointing line runs from the shoulder joint's pivot towards the target (a
direction, or a point in the scene); the pose puts the hand tip on that line at ``extend`` times
the arm's length from the shoulder (never past a target point) and lines the hand (wrist pivot to
hand tip) up with it, with the elbow slightly bent; among the poses that do so the solver
prefers the one nearest to a relaxed reference pose.

Directions (character's frame): ``left`` +X, ``right`` -X, ``up`` +Y, ``down`` -Y, ``forward``
+Z, ``back`` -Z.  Azimuth/elevation in degrees: azimuth 0 is straight ahead (+Z), positive
towards the character's left (+X), elevation positive up.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from olga.errors import OlgaError
from olga.maths import unit, vec3

DIRECTIONS = {
    "left": (1.0, 0.0, 0.0),
    "right": (-1.0, 0.0, 0.0),
    "up": (0.0, 1.0, 0.0),
    "down": (0.0, -1.0, 0.0),
    "forward": (0.0, 0.0, 1.0),
    "front": (0.0, 0.0, 1.0),
    "back": (0.0, 0.0, -1.0),
}
SIDES = ("left", "right")
#: residual weights of the pointing pose: mm of hand-tip error per unit of hand misalignment
#: (about mm per radian), and per joint range away from the relaxed pose
REACH_WEIGHT = 0.3  # mm of reach error worth one mm off the line, inverse
HAND_WEIGHT = 3.0
REST_WEIGHT = 8.0


class IKError(OlgaError, ValueError):
    """A chain or a target that inverse kinematics cannot work with."""


# ---------------------------------------------------------------------------- pure maths


def direction(azimuth: float, elevation: float) -> np.ndarray:
    """Unit vector ``(3,)`` for an azimuth and elevation in degrees (see the module docstring)."""
    az, el = math.radians(azimuth), math.radians(elevation)
    return np.array([math.sin(az) * math.cos(el), math.sin(el), math.cos(az) * math.cos(el)])


def angles(vector) -> tuple[float, float]:
    """``(azimuth, elevation)`` in degrees of a vector: the inverse of :func:`direction`."""
    x, y, z = (float(c) for c in np.asarray(vector, dtype=np.float64).reshape(3))
    return math.degrees(math.atan2(x, z)), math.degrees(math.atan2(y, math.hypot(x, z)))


def rotate(points: np.ndarray, pivots: np.ndarray, axis: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Rotate ``points (b, p, 3)`` about ``axis (3,)`` (unit) through ``pivots (b, p, 3)`` by
    ``theta (b, p)`` radians (Rodrigues, right-handed)."""
    x = points - pivots
    c, s = np.cos(theta)[..., None], np.sin(theta)[..., None]
    ax, ay, az = axis
    x0, x1, x2 = x[..., 0], x[..., 1], x[..., 2]
    kx = np.stack([ay * x2 - az * x1, az * x0 - ax * x2, ax * x1 - ay * x0], axis=-1)
    kd = (x0 * ax + x1 * ay + x2 * az)[..., None] * axis
    return pivots + x * c + kx * s + kd * (1.0 - c)


def distance_to_ray(points: np.ndarray, origin, direction_) -> np.ndarray:
    """Distance of ``points (..., 3)`` from the ray ``origin + s * direction`` (s >= 0)."""
    d = unit(direction_)
    x = np.asarray(points, dtype=np.float64) - np.asarray(origin, dtype=np.float64)
    s = np.maximum(x @ d, 0.0)
    return np.linalg.norm(x - s[..., None] * d, axis=-1)


# ---------------------------------------------------------------------------- kinematics


@dataclass(frozen=True)
class _Rotation:
    """One direct-mode rotation deformator as the kinematics need it."""

    param: int  # index into Kinematics.params
    axis: np.ndarray  # (3,) unit
    radians_per_unit: float
    v0: float
    pivot_point: np.ndarray | None  # (3,) fixed pivot, or
    pivot_probe: int | None  # the probe that follows the pivot vertex
    order: int  # index of the deformator in the character's evaluation order


@dataclass(frozen=True)
class Probe:
    """A point the kinematics follow: ``rest (3,)`` mm, moved as ``anchor`` (a vertex) is
    moved, by the deformators after evaluation step ``after`` only (``-1``: all of them).

    A point in front of an eye anchored to an eyeball vertex turns with the eye and the head; a
    joint's pivot anchored to the hand tip with ``after`` = the joint's last deformator moves
    with the joints above it only."""

    rest: tuple[float, float, float]
    anchor: int
    after: int = -1


class Kinematics:
    """The direct-mode rotations of ``character`` that move some probe points.

    ``params``: names, in the character's order, of every parameter with a rotation that moves
    a probe.  :meth:`points` gives the probes' positions for a batch of parameter vectors.
    """

    def __init__(self, character, probes: Sequence[Probe]):
        self.character = character
        self.probes = list(probes)
        steps = []  # (order, parameter, deformator)
        order = 0
        for p in character.parameters:
            for d in p.deformators:
                if d.kind == "rotation" and d.direct:
                    steps.append((order, p, d))
                order += 1
        # every vertex pivot is followed by a probe of its own
        self._extra: dict[int, int] = {}
        anchors = [pr.anchor for pr in self.probes]
        for _, _, d in steps:
            if d.pivot is not None and d.pivot.vertex is not None and d.pivot.vertex not in self._extra:
                v = int(d.pivot.vertex)
                self._extra[v] = len(self.probes) + len(self._extra)
                anchors.append(v)
        all_probes = self.probes + [
            Probe(vec3(character.rest_vertices[v]), v) for v in self._extra]
        self._all = all_probes
        self.rest = np.array([pr.rest for pr in all_probes], dtype=np.float64).reshape(-1, 3)
        weights, rotations, params = [], [], []
        for order, p, d in steps:
            w = _vertex_weights(d, [pr.anchor for pr in all_probes])
            w = np.where([order > pr.after for pr in all_probes], w, 0.0)
            if not np.any(w > 0):
                continue
            if p.name not in params:
                params.append(p.name)
            v0, v1 = d.drive
            amount = float(np.asarray(d.amount, dtype=np.float64).reshape(-1)[0])
            pivot = d.pivot
            rotations.append(_Rotation(
                params.index(p.name), unit(np.asarray(d.axis, dtype=np.float64)),
                math.radians(amount) / (v1 - v0), float(v0),
                None if pivot is None or pivot.vertex is not None
                else np.asarray(pivot.point, dtype=np.float64),
                None if pivot is None or pivot.vertex is None else self._extra[int(pivot.vertex)],
                order))
            weights.append(w)
        self.params: list[str] = params
        self._rotations = rotations
        self._weights = (np.array(weights, dtype=np.float64) if weights
                         else np.zeros((0, len(all_probes))))
        by_name = {p.name: p for p in character.parameters}
        self.lo = np.array([by_name[n].min for n in params], dtype=np.float64)
        self.hi = np.array([by_name[n].max for n in params], dtype=np.float64)
        self.neutral = np.array([by_name[n].neutral for n in params], dtype=np.float64)

    def index(self, name: str) -> int:
        return self.params.index(name)

    def vector(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """``(k,)`` parameter vector: ``values`` where given, neutral elsewhere."""
        q = self.neutral.copy()
        for name, v in (values or {}).items():
            if name in self.params:
                q[self.params.index(name)] = float(v)
        return q

    def points(self, values: np.ndarray) -> np.ndarray:
        """Probe positions ``(b, p, 3)`` for parameter vectors ``values (b, k)`` (or ``(k,)``,
        giving ``(p, 3)``); only the probes asked for at construction, not the pivot helpers."""
        q = np.asarray(values, dtype=np.float64)
        single = q.ndim == 1
        q = np.atleast_2d(q)
        b = q.shape[0]
        pts = np.broadcast_to(self.rest, (b,) + self.rest.shape).copy()
        for rot, w in zip(self._rotations, self._weights, strict=True):
            a = q[:, rot.param] - rot.v0
            if not np.any(a):
                continue
            theta = (a * rot.radians_per_unit)[:, None] * w[None, :]
            if rot.pivot_probe is not None:
                pivots = np.broadcast_to(pts[:, rot.pivot_probe:rot.pivot_probe + 1], pts.shape)
            elif rot.pivot_point is not None:
                pivots = np.broadcast_to(rot.pivot_point, pts.shape)
            else:
                pivots = np.zeros_like(pts)
            pts = rotate(pts, pivots, rot.axis, theta)
        out = pts[:, : len(self.probes)]
        return out[0] if single else out


def _vertex_weights(d, vertices: Sequence[int]) -> np.ndarray:
    """The influence weight of each of ``vertices`` in deformator ``d`` (0 if outside)."""
    v = np.asarray(vertices, dtype=np.int64)
    pos = np.searchsorted(d.indices, v)
    pos = np.clip(pos, 0, max(d.indices.size - 1, 0))
    if d.indices.size == 0:
        return np.zeros(v.size)
    hit = d.indices[pos] == v
    return np.where(hit, d.weights[pos].astype(np.float64), 0.0)


# ---------------------------------------------------------------------------- the solver


def solve(residuals: Callable[[np.ndarray], np.ndarray], q0, lo, hi, free=None, *,
          iterations: int = 60, tol: float = 1e-6) -> np.ndarray:
    """Minimise ``|residuals(q)|²`` over ``q`` within ``[lo, hi]`` (damped least squares).

    ``residuals`` maps ``(b, k)`` parameter vectors to ``(b, m)`` residuals (batched, so the
    forward-difference Jacobian is one call); ``free (k,) bool`` marks the parameters it may
    change.  Returns the best ``q (k,)`` found."""
    q = np.clip(np.asarray(q0, dtype=np.float64), lo, hi)
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    free = np.ones(q.size, bool) if free is None else np.asarray(free, bool)
    idx = np.nonzero(free)[0]
    if idx.size == 0:
        return q
    h = np.maximum(1e-4 * (hi[idx] - lo[idx]), 1e-6)
    lam = 1e-2
    r = residuals(q[None])[0]
    cost = float(r @ r)
    for _ in range(iterations):
        batch = np.repeat(q[None], idx.size, axis=0)
        # step away from the upper limit when there, so the difference stays inside the range
        sign = np.where(q[idx] + h > hi[idx], -1.0, 1.0)
        batch[np.arange(idx.size), idx] += sign * h
        jac = ((residuals(batch) - r[None]) / (sign * h)[:, None]).T  # (m, f)
        jtj = jac.T @ jac
        g = jac.T @ r
        improved = False
        for _ in range(8):
            a = jtj + lam * (np.diag(np.diag(jtj)) + 1e-9 * np.eye(idx.size))
            try:
                dq = -np.linalg.solve(a, g)
            except np.linalg.LinAlgError:
                lam *= 10.0
                continue
            trial = q.copy()
            trial[idx] = np.clip(q[idx] + dq, lo[idx], hi[idx])
            rt = residuals(trial[None])[0]
            ct = float(rt @ rt)
            if ct < cost:
                step = float(np.max(np.abs(trial - q)))
                q, r, cost = trial, rt, ct
                lam = max(lam * 0.3, 1e-7)
                improved = True
                break
            lam *= 10.0
        if not improved or step < tol:
            break
    return q


# ---------------------------------------------------------------------------- arms


def arm_parameters(side: str) -> list[str]:
    """The standard names of one arm's joint parameters, shoulder to wrist."""
    if side not in SIDES:
        raise IKError(f'bad arm "{side}": must be left or right')
    return [f"shoulder_{side}_pitch", f"shoulder_{side}_yaw", f"shoulder_{side}_roll",
            f"elbow_{side}", f"wrist_{side}_pitch", f"wrist_{side}_yaw"]


class Arm:
    """One arm of a character: kinematics of the hand tip, the wrist and the shoulder.

    Needs the landmark ``hand_tip_<side>`` and at least two of the arm's standard parameters
    (:func:`arm_parameters`) among the rotations that move it; raises :class:`IKError`
    otherwise."""

    def __init__(self, character, side: str):
        self.side = side
        names = arm_parameters(side)
        tip_name = f"hand_tip_{side}"
        if tip_name not in character.landmarks:
            raise IKError(f"character {character.name!r} has no landmark {tip_name!r} to point with")
        tip = int(character.landmarks[tip_name])
        rest_tip = vec3(character.rest_vertices[tip])
        probe = Kinematics(character, [Probe(rest_tip, tip)])
        chain = [n for n in names if n in probe.params]
        if len(chain) < 2:
            raise IKError(f"character {character.name!r}: the {side} arm needs at least two of "
                          f"{', '.join(names)} (found {', '.join(chain) or 'none'})")
        shoulder = _pivot_of(character, chain[0])
        wrist_params = [n for n in chain if n.startswith("wrist")]
        wrist = _pivot_of(character, wrist_params[-1]) if wrist_params else None
        probes = [Probe(rest_tip, tip)]
        if wrist is not None:
            after = max(_last_order(character, n) for n in wrist_params)
            probes.append(Probe(wrist, tip, after))
        self.kin = Kinematics(character, probes)
        self.chain = chain
        self.free = np.array([n in chain for n in self.kin.params])
        self.shoulder = np.asarray(shoulder, dtype=np.float64)
        self.has_wrist = wrist is not None
        self.length = float(np.linalg.norm(np.asarray(rest_tip) - self.shoulder))

    def tip(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """The hand tip ``(3,)`` mm for a pose (kinematics only)."""
        return self.kin.points(self.kin.vector(values))[0]

    def reference(self) -> np.ndarray:
        """The relaxed pose the solver leans towards: the neutral pose, elbow a little bent."""
        q = self.kin.neutral.copy()
        name = f"elbow_{self.side}"
        if name in self.kin.params:
            i = self.kin.index(name)
            span = self.kin.hi[i] - self.kin.lo[i]
            bend = q[i] + 0.12 * span if abs(self.kin.hi[i]) >= abs(self.kin.lo[i]) else q[i] - 0.12 * span
            q[i] = np.clip(bend, self.kin.lo[i], self.kin.hi[i])
        return q

    def pose(self, target_direction, *, reach: float | None = None, extend: float = 0.97,
             base: Mapping[str, float] | None = None) -> dict[str, float]:
        """Joint values ``{param: value}`` of the arm's chain pointing along ``target_direction
        (3,)`` from the shoulder, the hand tip at ``reach`` mm (default ``extend`` times the
        arm's length) from the shoulder.  ``base``: values of the other parameters."""
        d = unit(np.asarray(target_direction, dtype=np.float64).reshape(3))
        if not np.any(d):
            raise IKError("a pointing direction cannot be the zero vector")
        dist = self.length * extend if reach is None else float(reach)
        q_ref = self.reference()
        span = np.maximum(self.kin.hi - self.kin.lo, 1e-6)
        base_q = self.kin.vector(base)

        def residuals(q):
            pts = self.kin.points(q)
            tip = pts[:, 0]
            # the tip on the pointing line (hard), at the wanted reach along it (softer)
            rel = tip - self.shoulder
            along = rel @ d
            parts = [rel - along[:, None] * d, REACH_WEIGHT * (along - dist)[:, None]]
            if self.has_wrist:
                hand = unit(tip - pts[:, 1])
                parts.append(HAND_WEIGHT * (hand - d))
            parts.append(REST_WEIGHT * (q - q_ref) / span)
            return np.concatenate(parts, axis=1)

        best, best_cost = None, math.inf
        starts = [np.where(self.free, q_ref, base_q)] + self._starts(residuals, q_ref, base_q)
        for q0 in starts:
            q = solve(residuals, q0, self.kin.lo, self.kin.hi, self.free, iterations=30,
                      tol=1e-2)
            r = residuals(q[None])[0]
            cost = float(r @ r)
            if cost < best_cost:
                best, best_cost = q, cost
        # polish the winner: the coarse tolerance above is enough to rank starts, not to finish
        best = solve(residuals, best, self.kin.lo, self.kin.hi, self.free, iterations=40,
                     tol=1e-4)
        return {n: float(best[self.kin.index(n)]) for n in self.chain}

    def _starts(self, residuals, q_ref, base_q, n: int = 384, keep: int = 2) -> list[np.ndarray]:
        """Starts for the solver: the best few of a grid over the shoulder's two raising axes
        (the rest relaxed) and of random poses, far enough apart to lead to different minima.
        Fixed seed: a pose is always the same for the same target."""
        free = np.nonzero(self.free)[0]
        rng = np.random.default_rng(0)
        q = np.repeat(np.where(self.free, q_ref, base_q)[None], n, axis=0)
        q[: n // 2, free] = rng.uniform(self.kin.lo[free], self.kin.hi[free], (n // 2, free.size))
        raising = [self.kin.index(c) for c in self.chain
                   if c.endswith(("_pitch", "_roll")) and c.startswith("shoulder")]
        if len(raising) == 2:
            i, j = raising
            k = int(math.sqrt(n - n // 2))
            a, b = np.meshgrid(np.linspace(self.kin.lo[i], self.kin.hi[i], k),
                               np.linspace(self.kin.lo[j], self.kin.hi[j], k), indexing="ij")
            q[n // 2: n // 2 + k * k, i] = a.reshape(-1)
            q[n // 2: n // 2 + k * k, j] = b.reshape(-1)
        r = residuals(q)
        order = np.argsort(np.einsum("ij,ij->i", r, r))
        span = np.maximum(self.kin.hi - self.kin.lo, 1e-6)
        chosen: list[np.ndarray] = []
        for idx in order:
            cand = q[idx]
            if all(np.max(np.abs(cand - c) / span) > 0.25 for c in chosen):
                chosen.append(cand)
            if len(chosen) == keep:
                break
        return chosen


def _pivot_of(character, name: str) -> tuple[float, float, float]:
    p = character.param(name)
    if p.joint is not None:
        for j in character.joints:
            if j.name == p.joint:
                return j.pivot
    for d in p.deformators:
        if d.kind == "rotation" and d.pivot is not None:
            return d.pivot.resolve(character.rest_vertices)
    raise IKError(f"parameter {name} has no joint pivot")


def _last_order(character, name: str) -> int:
    """The evaluation step of the last deformator of parameter ``name``."""
    order, last = 0, -1
    for p in character.parameters:
        for _ in p.deformators:
            if p.name == name:
                last = order
            order += 1
    return last


# ---------------------------------------------------------------------------- gaze


class Gaze:
    """Eyes and head of a character: where they look, and the pose that looks at a point.

    The eyes turn with ``gaze_yaw``/``gaze_pitch`` (direct rotations of the eyeballs), the head
    with ``neck_yaw``/``neck_pitch``; either may be missing.  The eye is followed by two probes
    anchored to an eyeball vertex: its centre (the gaze rotation's pivot) and a point 100 mm in
    front of it at rest (the eyes look towards +Z in the neutral pose)."""

    EYE = ("gaze_yaw", "gaze_pitch")
    HEAD = ("neck_yaw", "neck_pitch")

    def __init__(self, character):
        self.character = character
        eye_param = next((character.param(n) for n in self.EYE if character.has_param(n)), None)
        rots = []
        if eye_param is not None:
            rots = [d for d in eye_param.deformators
                    if d.kind == "rotation" and d.direct and d.indices.size and d.pivot is not None]
        probes = []
        for rot in rots[:2]:  # one pair of probes per eye (both eyes: the cyclopean gaze)
            anchor = int(rot.indices[int(np.argmax(rot.weights))])
            centre = np.asarray(rot.pivot.resolve(character.rest_vertices), dtype=np.float64)
            probes += [Probe(tuple(centre), anchor),
                       Probe(tuple(centre + (0.0, 0.0, 100.0)), anchor)]
        if not probes:  # no eyes that turn: the head carries the gaze, from between the eyes
            centre = _eyes_centre(character)
            anchor = _head_anchor(character, centre)
            if anchor is not None:
                probes = [Probe(tuple(centre), anchor),
                          Probe(tuple(centre + (0.0, 0.0, 100.0)), anchor)]
        self.available = [n for n in self.EYE + self.HEAD if character.has_param(n)]
        self.kin = Kinematics(character, probes) if probes else None
        self.centre = _eyes_centre(character) if not probes else np.mean(
            [p.rest for p in probes[::2]], axis=0)

    def _eyes(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Eye centres and unit gaze directions ``(b, e, 3)`` for ``q (b, k)``."""
        pts = self.kin.points(q)
        centres, fronts = pts[:, 0::2], pts[:, 1::2]
        return centres, unit(fronts - centres)

    def origin(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """The point between the eyes ``(3,)`` for a pose."""
        if self.kin is None:
            return self.centre.copy()
        return self._eyes(self.kin.vector(values)[None])[0][0].mean(axis=0)

    def looking(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """The unit gaze direction ``(3,)`` for a pose (the mean of the eyes')."""
        if self.kin is None:
            return np.array([0.0, 0.0, 1.0])
        return unit(self._eyes(self.kin.vector(values)[None])[1][0].mean(axis=0))

    def pose(self, target, *, head: float = 0.6, base: Mapping[str, float] | None = None) -> dict:
        """``{param: value}`` of gaze and neck parameters that look at ``target (3,)`` mm: the
        head turns ``head`` (0..1) of the way, the eyes the rest (within their ranges)."""
        target = np.asarray(target, dtype=np.float64).reshape(3)
        base = dict(base or {})
        out: dict[str, float] = {}
        if self.kin is None:
            return out
        head_params = [n for n in self.HEAD if n in self.kin.params]
        eye_params = [n for n in self.EYE if n in self.kin.params]
        q = self.kin.vector(base)
        for n in eye_params + head_params:
            q[self.kin.index(n)] = self.kin.neutral[self.kin.index(n)]
        span = np.maximum(self.kin.hi - self.kin.lo, 1e-6)

        def aim(q, goal):
            centres, looks = self._eyes(q)
            return 100.0 * (looks - unit(goal - centres)).reshape(len(q), -1)

        if head_params and head > 0:
            az, el = angles(target - self.origin(base))
            partial = self.origin(base) + direction(az * head, el * head) * 1000.0
            free = np.array([n in head_params for n in self.kin.params])

            def r_head(qq):
                reg = 2.0 * (qq - self.kin.neutral) / span * free
                return np.concatenate([aim(qq, partial), reg], axis=1)
            q = solve(r_head, q, self.kin.lo, self.kin.hi, free)
        if eye_params:
            free = np.array([n in eye_params for n in self.kin.params])
            q = solve(lambda qq: aim(qq, target), q, self.kin.lo, self.kin.hi, free)
        elif head_params:  # no eyes: the head does all of it
            free = np.array([n in head_params for n in self.kin.params])
            q = solve(lambda qq: aim(qq, target), q, self.kin.lo, self.kin.hi, free)
        for n in eye_params + head_params:
            out[n] = float(q[self.kin.index(n)])
        return out


def _eyes_centre(character) -> np.ndarray:
    pts = [character.rest_vertices[i] for n, i in character.landmarks.items()
           if n.startswith("eye") and ("center" in n or "centre" in n or n in ("eye_left", "eye_right"))]
    if pts:
        return np.mean(np.asarray(pts, dtype=np.float64), axis=0)
    lo, hi = character.bounds()
    return np.array([(lo[0] + hi[0]) / 2, lo[1] + 0.8 * (hi[1] - lo[1]), hi[2]], dtype=np.float64)


def _head_anchor(character, centre) -> int | None:
    for name in ("neck_yaw", "neck_pitch"):
        if character.has_param(name):
            for d in character.param(name).deformators:
                if d.kind == "rotation" and d.indices.size:
                    return int(d.indices[int(np.argmax(d.weights))])
    return None


# ---------------------------------------------------------------------------- one place for both


def cached(character, kind: str, side: str | None = None):
    """An :class:`Arm` or :class:`Gaze` of ``character``, built once (derived data: it is kept
    on the character's ``_ik`` cache and can be thrown away)."""
    cache = character.__dict__.setdefault("_ik_cache", {})
    key = (kind, side)
    if key not in cache:
        if kind != "arm":
            cache[key] = Gaze(character)
        elif side is None:
            raise IKError("an arm is on one side: give side 'left' or 'right'")
        else:
            cache[key] = Arm(character, side)
    return cache[key]
