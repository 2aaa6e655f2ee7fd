"""The evaluation plan: a character's deformators laid out for speed (derived data).

:func:`olga.deform.apply` is the reference: one deformator on homogeneous rows in the file's
vertex order, with a gather and a scatter of its influence.  A :class:`Plan` evaluates the same
ordered deformators with the same maths, faster, by changing only the layout:

1. **A working vertex order** in which every influence is a few contiguous runs.  Vertices are
   grouped into *cells* (vertices influenced by the same set of deformators are
   interchangeable); the cells are put in a row that changes as few memberships as possible
   from one cell to the next (a nearest-neighbour tour over the Hamming distances of the
   membership vectors, improved by 2-opt within a fixed amount of work, so the order never depends on the time).  Runs of the same
   deformator closer than :data:`MERGE_GAP` vertices are merged; the vertices in between get
   weight 0, which leaves them bit-for-bit unchanged.
2. **Steps that work on views.**  A run is a slice of the working array, so a step reads and
   writes its rows in place (no gather, no scatter) in float32: an affine step is
   ``x + w (x M - x)``, the reference's arithmetic in its order; a weighted rotation is one
   projection onto the rotation plane, the per-vertex turn and one product back, added as a
   displacement.  A deformator whose
   influence still splits into more than :data:`MAX_RUNS` runs falls back to a gather of its
   rows (16-byte records) in the working order.
3. **One gather back** into the file's vertex order at the end.

Control points are resolved on the working array through the same order, so target mode,
parameter combinations and everything :mod:`olga.deform` promises hold unchanged.  Results
equal the reference to float32 rounding (``tests/test_deform.py`` checks both paths on mixed
synthetic rigs, combined parameters and the characters' own rigs).

Adding a deformator kind: write a :class:`Step` subclass (``prepare`` what it needs per run,
``apply(pos4, activation)`` on the working array) and register its builder in :data:`STEPS`;
kinds without an entry use :class:`ReferenceStep`, which calls :func:`olga.deform.apply` on the
working array (correct, not fast).

Conventions: homogeneous rows ``(n, 4) float32`` (w = 1); ``order (n,) int64`` maps working
position -> file vertex, ``rank (n,) int64`` the inverse.
"""

from __future__ import annotations

import copy
import threading
from collections.abc import Callable, Iterator

import numpy as np
from numpy.typing import NDArray

from olga import deform
from olga.deform import Deformator, PointRef

#: runs of one deformator closer than this many vertices are merged into one slice (weight 0
#: in between): a numpy call costs about as much as a pass over a few hundred rows
MERGE_GAP = 192
#: a deformator with more runs than this after merging is gathered instead
MAX_RUNS = 12
#: how many candidate moves the 2-opt improvement of the cell order may look at when a plan is
#: built (a count, not a time, so the order is the same on every run).  The 224 cells of
#: ``olga bench deform`` converge in about 100,000 (0.1 s here), Olga's 42 cells in a few
#: thousand; at the 2,048-cell limit this is half a pass, about 0.2 s.
ORDER_WORK = 1_000_000
#: above this many cells the tour (a cells x cells distance matrix) is not built: the cells are
#: sorted by their membership bits instead (deformators in evaluation order as the keys)
MAX_TOUR_CELLS = 2048

_ROW = np.dtype((np.void, 16))


# --------------------------------------------------------------------------- vertex order


def membership_cells(n: int, influences: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Group the ``n`` vertices by the set of influences they belong to.

    Returns ``(cell_of_vertex (n,) int64, members (c, m) bool)``: ``members[c, j]`` says
    whether cell ``c`` lies in influence ``j``."""
    m = len(influences)
    words = max((m + 62) // 63, 1)
    keys = np.zeros((n, words), dtype=np.uint64)
    for j, idx in enumerate(influences):
        keys[idx, j // 63] |= np.uint64(1 << (j % 63))
    if words == 1:
        cells, cell_of = np.unique(keys[:, 0], return_inverse=True)
        cells = cells[:, None]
    else:
        records = np.ascontiguousarray(keys).view(np.dtype((np.void, 8 * words))).reshape(-1)
        cells, cell_of = np.unique(records, return_inverse=True)
        cells = cells.view(np.uint64).reshape(-1, words)
    bit = np.arange(m)
    members = (cells[:, bit // 63] >> (bit % 63).astype(np.uint64)) & np.uint64(1)
    return np.asarray(cell_of).reshape(-1).astype(np.int64), members.astype(bool)


def cell_tour(members: np.ndarray, work: int = ORDER_WORK) -> np.ndarray:
    """An order of the cells (``(c,) int64``) with few membership changes between neighbours:
    a nearest-neighbour path from the cell in the fewest influences, then 2-opt moves while
    they shorten it, for at most ``work`` candidate moves looked at.  The number of runs of all
    influences together is half the path's Hamming length (plus the runs at the ends).

    The result depends on ``members`` alone (never on the time or the machine's load), so one
    character always gets the same vertex order and so the same float32 rounding: two exports
    of one take are bit-identical."""
    c = len(members)
    if c <= 2:
        return np.arange(c, dtype=np.int64)
    if c > MAX_TOUR_CELLS:  # the matrix would be too big: a plain sort by membership
        return np.lexsort(~members.T[::-1]).astype(np.int64)
    a = members.astype(np.float32)
    hamming = a @ (1.0 - a).T
    hamming += hamming.T
    start = int(np.argmin(a.sum(axis=1)))
    path = np.empty(c, dtype=np.int64)
    path[0] = start
    left = np.ones(c, dtype=bool)
    left[start] = False
    for i in range(1, c):
        row = np.where(left, hamming[path[i - 1]], np.inf)
        path[i] = int(np.argmin(row))
        left[path[i]] = False
    improved = True
    while improved and work > 0:
        improved = False
        for i in range(1, c - 1):
            # reverse path[i..j]: edges (i-1, i) and (j, j+1) become (i-1, j) and (i, j+1)
            prev, first = path[i - 1], path[i]
            last = path[i + 1:]
            after = np.append(path[i + 2:], -1)
            tail = np.where(after >= 0, hamming[last, after.clip(0)] - hamming[first, after.clip(0)], 0.0)
            gain = hamming[prev, first] - hamming[prev, last] + tail
            j = int(np.argmax(gain))
            if gain[j] > 0.5:
                end = i + 1 + j
                path[i:end + 1] = path[i:end + 1][::-1].copy()
                improved = True
            work -= c - i
            if work <= 0:
                break
    return path


def working_order(n: int, influences: list[np.ndarray], work: int = ORDER_WORK) -> np.ndarray:
    """``order (n,) int64``: working position -> file vertex, with every influence in few
    contiguous runs (vertices keep their file order within a cell)."""
    if not influences:
        return np.arange(n, dtype=np.int64)
    cell_of, members = membership_cells(n, influences)
    tour = cell_tour(members, work)
    position = np.empty(len(tour), dtype=np.int64)
    position[tour] = np.arange(len(tour))
    return np.argsort(position[cell_of], kind="stable").astype(np.int64)


def runs(sorted_positions: np.ndarray, gap: int = MERGE_GAP) -> list[tuple[int, int]]:
    """Half-open ``[(start, stop), ...]`` covering ``sorted_positions``, runs closer than
    ``gap`` merged."""
    if sorted_positions.size == 0:
        return []
    cut = np.flatnonzero(np.diff(sorted_positions) > gap + 1)
    starts = np.r_[sorted_positions[0], sorted_positions[cut + 1]]
    stops = np.r_[sorted_positions[cut], sorted_positions[-1]] + 1
    return [(int(a), int(b)) for a, b in zip(starts, stops, strict=True)]


# --------------------------------------------------------------------------- steps


def _remap(ref: PointRef | None, rank: np.ndarray) -> PointRef | None:
    if ref is None or ref.vertex is None:
        return ref
    return PointRef(vertex=int(rank[ref.vertex]), landmark=ref.landmark)


#: what :meth:`Step.blocks` gives per block of rows: ``write_back(y4)`` stores the new rows of
#: gathered ones; None when the rows are a view of the working array (written in place)
WriteBack = Callable[[np.ndarray], None] | None


class Step:
    """One deformator on the working array.  ``d`` is the original; ``work`` the same
    deformator with its influence and control points in working positions (what the maths of
    :mod:`olga.deform` is called with)."""

    def __init__(self, d: Deformator, rank: np.ndarray):
        self.d = d
        #: the deformator's version when the step was made (the step is stale once it moved)
        self.version = d.version
        positions = rank[d.indices]
        sort = np.argsort(positions, kind="stable")
        positions = positions[sort]
        weights = d.weights[sort]
        work = copy.copy(d)  # checked already: only the vertex numbering changes
        work.indices, work.weights = positions, weights
        if d.offsets is not None:  # per-influence rows follow the sort
            work.offsets = np.ascontiguousarray(d.offsets[sort])
        work.pivot, work.prototype, work.target = (
            _remap(d.pivot, rank), _remap(d.prototype, rank), _remap(d.target, rank))
        work.prepare()
        self.work = work
        self.runs = runs(positions)
        self.gather = len(self.runs) > MAX_RUNS
        #: ``(k,) int64`` working positions of the influence, sorted (a gathered step reads
        #: and writes its rows through them)
        self.index = positions
        self.run_weights: list[NDArray[np.float32]] = []
        if self.gather:
            self.run_weights = [weights]
        else:
            for a, b in self.runs:
                w = np.zeros(b - a, dtype=np.float32)
                lo, hi = np.searchsorted(positions, (a, b))
                w[positions[lo:hi] - a] = weights[lo:hi]
                self.run_weights.append(w)
        self.prepare()

    def prepare(self) -> None:
        """Per-run data of the kind (called once, after ``runs`` and ``run_weights``)."""

    def blocks(self, pos4: np.ndarray) -> Iterator[tuple[np.ndarray, int, WriteBack]]:
        """``(rows (k, 4) float32 view or gathered copy, run number, write_back)`` per run."""
        if self.gather:
            rows = pos4.view(_ROW).reshape(-1)
            x4 = rows[self.index].view(np.float32).reshape(-1, 4)

            def back(y4: np.ndarray, rows: np.ndarray = rows, index: np.ndarray = self.index
                     ) -> None:
                rows[index] = y4.view(_ROW).reshape(-1)

            yield x4, 0, back
            return
        for i, (a, b) in enumerate(self.runs):
            yield pos4[a:b], i, None

    @staticmethod
    def add_shift(x4: np.ndarray, shift: np.ndarray, back: WriteBack) -> None:
        """Add ``shift (k, 4) float32`` to the rows ``x4`` of a block of :meth:`blocks`: in
        place on a view, else through ``back`` (``shift`` is overwritten with the sum)."""
        if back is None:
            x4 += shift
        else:
            shift += x4
            back(shift)

    def apply(self, pos4: np.ndarray, activation: float) -> None:
        """Apply the step with activation A to the working rows ``pos4`` in place."""
        raise NotImplementedError


class AffineStep(Step):
    """Scaling, translation, pull and rotations whose weights are all 1: one affine matrix M
    for a vertex of weight 1, applied as ``x + w (x M - x)`` (``x M`` where every row of the
    run is in the influence with weight 1), the reference's arithmetic in the same order."""

    def prepare(self) -> None:
        self.w4 = []
        self.rigid = []
        for w in self.run_weights:
            w4 = np.zeros((len(w), 4), dtype=np.float32)
            w4[:, :3] = w[:, None]
            self.w4.append(w4)
            self.rigid.append(bool(np.all(w == 1.0)))

    def apply(self, pos4: np.ndarray, activation: float) -> None:
        d = self.work
        m = deform.full_transform(d, deform.amount(d, pos4), activation, pos4)
        if m is None:
            return
        for x4, i, back in self.blocks(pos4):
            y4 = x4 @ m
            if self.rigid[i]:
                if back is None:
                    x4[...] = y4
                else:
                    back(y4)
                continue
            y4 -= x4  # the reference's blend, x + w (x M - x), with the same roundings
            y4 *= self.w4[i]
            self.add_shift(x4, y4, back)


class WeightedRotationStep(Step):
    """A rotation where each vertex turns by its own angle theta * A * wi about the axis
    through the pivot: the rows are projected onto the plane of the turn (coordinates a, b in
    an orthonormal frame u, v around the pivot), turned, and the change in (a, b) is mapped
    back and added, so a vertex of weight 0 keeps its position bit for bit."""

    def prepare(self) -> None:
        self.w1 = [np.ascontiguousarray(w, dtype=np.float32) for w in self.run_weights]

    def apply(self, pos4: np.ndarray, activation: float) -> None:
        d = self.work
        axis, angle = deform.amount(d, pos4)
        if angle == 0.0:
            return
        if d.pivot is None:
            raise deform.missing_point(d, "pivot")
        frame = deform.orthonormal_frame(axis)  # columns u, v, k
        pivot = np.asarray(d.pivot.resolve(pos4))
        to_plane = np.zeros((4, 2), dtype=np.float32)
        to_plane[:3] = frame[:, :2]
        to_plane[3] = -pivot @ frame[:, :2]
        from_plane = np.zeros((2, 4), dtype=np.float32)
        from_plane[:, :3] = frame[:, :2].T
        turn = np.float32(angle * activation)
        for x4, i, back in self.blocks(pos4):
            ab = to_plane.T @ x4.T  # (2, k): a and b as contiguous rows
            theta = self.w1[i] * turn
            cos_1 = np.cos(theta)
            cos_1 -= 1.0
            sin = np.sin(theta)
            a, b = ab
            da = a * cos_1
            da -= b * sin
            db = a * sin
            db += b * cos_1
            ab[0], ab[1] = da, db
            self.add_shift(x4, ab.T @ from_plane, back)


class MorphStep(Step):
    """A morph (per-vertex offsets, a blendshape): ``x += A * Xp * w * offset`` on each run,
    the offsets laid out per run like the weights (zero rows in the gaps)."""

    def prepare(self) -> None:
        self.off4: list[NDArray[np.float32]] = []
        positions, off4 = self.work.indices, self.work._off4
        if off4 is None:
            raise ValueError(deform.check(self.work) or "a morph without offsets")
        if self.gather:
            self.off4.append(off4)
            return
        for a, b in self.runs:
            o = np.zeros((b - a, 4), dtype=np.float32)
            lo, hi = np.searchsorted(positions, (a, b))
            o[positions[lo:hi] - a] = off4[lo:hi]
            self.off4.append(o)

    def apply(self, pos4: np.ndarray, activation: float) -> None:
        k = activation * deform.morph_scale(self.work, pos4)
        if k == 0.0:
            return
        k32 = np.float32(k)
        if self.gather:
            pos4[self.index] += self.off4[0] * k32
            return
        for (a, b), o in zip(self.runs, self.off4, strict=True):
            pos4[a:b] += o * k32


class ReferenceStep(Step):
    """Any kind without a fast path: :func:`olga.deform.apply` on the working array."""

    def apply(self, pos4: np.ndarray, activation: float) -> None:
        deform.apply(pos4, self.work, activation)


def _rotation(d: Deformator, rank: np.ndarray) -> Step:
    if d._rigid:
        return AffineStep(d, rank)
    return WeightedRotationStep(d, rank)


#: kind -> builder of its step (``builder(deformator, rank) -> Step``)
STEPS = {
    "rotation": _rotation,
    "scaling": AffineStep,
    "translation": AffineStep,
    "pull": AffineStep,
    "morph": MorphStep,
}


def step_for(d: Deformator, rank: np.ndarray) -> Step:
    return STEPS.get(d.kind, ReferenceStep)(d, rank)


# --------------------------------------------------------------------------- the plan


class Plan:
    """The ordered deformators of a character, ready to evaluate fast.

    ``rest_vertices (n, 3)``; ``deformators``: the evaluation order.  :meth:`evaluate` takes
    one activation per deformator (0 skips it) and returns ``(n, 4) float32`` homogeneous rows
    in the file's vertex order, a new array."""

    def __init__(self, rest_vertices: np.ndarray, deformators: list[Deformator],
                 work: int = ORDER_WORK):
        rest = np.asarray(rest_vertices, dtype=np.float32).reshape(-1, 3)
        self.rest = rest_vertices  # what the plan was made for (see plan_for)
        self.n = len(rest)
        self.deformators = list(deformators)
        self.order = working_order(self.n, [d.indices for d in self.deformators], work)
        self.rank = np.empty(self.n, dtype=np.int64)
        self.rank[self.order] = np.arange(self.n)
        self.rest4 = deform.homogeneous(rest[self.order])
        self.steps = [step_for(d, self.rank) for d in self.deformators]

    def updated(self, deformators: list[Deformator]) -> Plan:
        """A plan for ``deformators`` (as many as this plan's) on the same vertex order: the
        steps of unchanged deformator objects are kept, the others rebuilt.  The editor
        replaces one deformator per brush dab; this costs one step, not a new order."""
        deformators = list(deformators)
        if len(deformators) != len(self.deformators):
            raise ValueError("updated() keeps the number of deformators")
        if all(a is b and s.version == a.version
               for a, b, s in zip(deformators, self.deformators, self.steps, strict=True)):
            return self
        new = object.__new__(Plan)
        new.n, new.order, new.rank, new.rest4 = self.n, self.order, self.rank, self.rest4
        new.rest = self.rest
        new.deformators = deformators
        new.steps = [old if old.d is d and old.version == d.version else step_for(d, self.rank)
                     for old, d in zip(self.steps, deformators, strict=True)]
        return new

    def stats(self) -> dict:
        """How well the order worked: runs per deformator, share of rows processed that are
        not in the influence, deformators gathered."""
        sliced = [s for s in self.steps if not s.gather]
        rows = sum(b - a for s in sliced for a, b in s.runs)
        wanted = sum(s.d.indices.size for s in sliced)
        return {
            "deformators": len(self.steps),
            "runs_mean": round(float(np.mean([len(s.runs) for s in self.steps])), 2) if self.steps else 0.0,
            "runs_max": max((len(s.runs) for s in self.steps), default=0),
            "padding": round(rows / wanted - 1.0, 4) if wanted else 0.0,
            "gathered": len(self.steps) - len(sliced),
        }

    def evaluate_working(self, activations) -> np.ndarray:
        """The deformed rows in the working order (``(n, 4) float32``, a new array)."""
        pos4 = self.rest4.copy()
        for step, a in zip(self.steps, activations, strict=True):
            if a != 0.0 and step.d.indices.size:
                step.apply(pos4, a)
        return pos4

    def evaluate(self, activations) -> np.ndarray:
        pos4 = self.evaluate_working(activations)
        rows = pos4.view(_ROW).reshape(-1)
        return rows[self.rank].view(np.float32).reshape(-1, 4)


#: the last few plans built, so a character rebuilt around the same rest vertices (the editor
#: makes a new Character for every edit) reuses the vertex order
_recent: list[Plan] = []
_recent_lock = threading.Lock()  # characters are evaluated on other threads too (detached())


def _same_array(a: np.ndarray, b: np.ndarray) -> bool:
    """The same memory seen as the same array (views made by ``reshape`` are new objects; the
    plan holds a reference, so the memory cannot have been reused by another array)."""
    return a is b or (a.shape == b.shape and a.dtype == b.dtype and a.strides == b.strides
                      and a.__array_interface__["data"][0] == b.__array_interface__["data"][0])


def remember(plan: Plan) -> None:
    """Put ``plan`` first among the recent plans (it is in use)."""
    with _recent_lock:
        if _recent and _recent[0] is plan:
            return
        if plan in _recent:
            _recent.remove(plan)
        _recent.insert(0, plan)
        del _recent[4:]


def plan_for(rest_vertices: np.ndarray, deformators: list[Deformator]) -> Plan:
    """A plan for ``deformators`` on ``rest_vertices``: one of the recent plans made for the
    same rest-vertex array and as many deformators, updated (:meth:`Plan.updated`), else a new
    one."""
    deformators = list(deformators)
    with _recent_lock:
        recent = list(_recent)
    for plan in recent:
        if _same_array(plan.rest, rest_vertices) and len(plan.deformators) == len(deformators):
            plan = plan.updated(deformators)
            remember(plan)
            return plan
    plan = Plan(rest_vertices, deformators)
    remember(plan)
    return plan
