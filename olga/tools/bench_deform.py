"""Deformation benchmark.

(a) olga: a 100,000-vertex mesh with 40 deformators of mixed types, each on 5 % of the
vertices, all active; (b) the dense scheme, where every parameter modifies every vertex (zero
weights elsewhere); (c) the memory floor: a plain numpy copy of the bytes olga's evaluation must
read and write.  Also the full rig of the default character (Olga) with every parameter active.
All measured in the same run; medians.
"""

from __future__ import annotations

import time

import numpy as np

from olga.character import Character, Parameter, Part
from olga.deform import Deformator, PointRef

KINDS = ("rotation", "scaling", "translation", "pull")


def grid_mesh(n_side: int) -> tuple[np.ndarray, np.ndarray]:
    """A wavy square sheet of ``n_side**2`` vertices, mm."""
    u = np.linspace(-500.0, 500.0, n_side)
    x, y = np.meshgrid(u, u)
    z = 20.0 * np.sin(x / 70.0) * np.cos(y / 90.0)
    v = np.stack([x, y, z], -1).reshape(-1, 3).astype(np.float32)
    i = np.arange(n_side - 1)
    a = (i[:, None] * n_side + i[None, :]).reshape(-1)
    tris = np.concatenate([np.stack([a, a + 1, a + n_side], 1),
                           np.stack([a + 1, a + n_side + 1, a + n_side], 1)])
    return v, tris.astype(np.uint32)


def bench_character(n_vertices=100_000, n_deformators=40, share=0.05, seed=7) -> Character:
    rng = np.random.default_rng(seed)
    side = int(round(np.sqrt(n_vertices)))
    v, tris = grid_mesh(side)
    k = int(share * len(v))
    params = []
    for i in range(n_deformators):
        centre = v[rng.integers(len(v))]
        d2 = np.sum((v[:, :2] - centre[:2]) ** 2, axis=1)
        idx = np.sort(np.argpartition(d2, k)[:k])
        r = np.sqrt(d2[idx].max())
        w = np.clip(1.2 - np.sqrt(d2[idx]) / r, 0.0, 1.0).astype(np.float32)
        proto = int(idx[np.argmin(d2[idx])])
        kind = KINDS[i % 4]
        target = PointRef.at(centre + rng.normal(0, 30, 3))
        extra = {"axis": (0.0, 0.0, 1.0)} if kind == "rotation" else {}
        pivot = PointRef.at(centre + (40.0, 0.0, 0.0)) if kind in ("rotation", "scaling") else None
        d = Deformator(kind, idx, w, pivot=pivot, prototype=PointRef(vertex=proto), target=target,
                       **extra)
        params.append(Parameter(f"p{i}", "%", 0, 100, 0, "other", "", [d]))
    return Character("bench", v, tris, [Part("sheet", 0, len(tris))], params)


def dense_evaluate(rest: np.ndarray, dense: list[tuple[Deformator, np.ndarray]], a: float):
    """The dense scheme: each deformator transforms every vertex (zero weights elsewhere)."""
    from olga import deform

    pos4 = deform.homogeneous(rest)
    for d, _ in dense:
        deform.apply(pos4, d, a)
    return pos4


def densify(character: Character) -> list[tuple[Deformator, np.ndarray]]:
    n = character.n_vertices
    out = []
    for p in character.parameters:
        for d in p.deformators:
            w = np.zeros(n, np.float32)
            w[d.indices] = d.weights
            full = Deformator(d.kind, np.arange(n), w, pivot=d.pivot, prototype=d.prototype,
                              target=d.target, axis=d.axis, axes=d.axes, amount=d.amount,
                              drive=d.drive)
            full._rigid = False  # the dense scheme has no notion of rigid influence
            out.append((full, w))
    return out


def median_ms(fn, repeat: int) -> float:
    fn()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1000.0 * float(np.median(times))


def floor_bytes(character: Character) -> int:
    """Bytes one evaluation must read and write: the rest copy (read + write) and, per
    deformator, its vertices (read + write), indices and weights (read)."""
    total = 2 * 16 * character.n_vertices  # copy of the rest pose (homogeneous rows)
    for p in character.parameters:
        for d in p.deformators:  # rows read and written, indices and weights read
            total += d.indices.size * (2 * 16 + 8 + 4)
    return total


def full_rig_values(character: Character) -> dict[str, float]:
    """Every parameter active: 70 % of the way from neutral to its far end."""
    out = {}
    for p in character.parameters:
        far = p.max if p.max - p.neutral >= p.neutral - p.min else p.min
        out[p.name] = p.neutral + 0.7 * (far - p.neutral)
    return out


def run(as_json: bool = False) -> dict:
    c = bench_character()
    values = {p.name: 80.0 for p in c.parameters}
    olga_ms = median_ms(lambda: c.evaluate_homogeneous(values), 50)
    olga3_ms = median_ms(lambda: c.evaluate(values), 50)
    dense = densify(c)
    dense_ms = median_ms(lambda: dense_evaluate(c.rest_vertices, dense, 0.8), 7)
    nbytes = floor_bytes(c)
    src = np.ones(nbytes // 4, np.float32)
    dst = np.empty_like(src)
    floor_ms = median_ms(lambda: np.copyto(dst, src), 50)
    result = {
        "vertices": c.n_vertices,
        "deformators": sum(len(p.deformators) for p in c.parameters),
        "influence_share": 0.05,
        "olga_ms": round(olga_ms, 4),
        "olga_xyz_ms": round(olga3_ms, 4),
        "dense_ms": round(dense_ms, 4),
        "floor_ms": round(floor_ms, 4),
        "floor_bytes": nbytes,
        "dense_over_olga": round(dense_ms / olga_ms, 2),
        "olga_over_floor": round(olga_ms / floor_ms, 2),
    }
    try:
        from olga import charfile, paths

        rig = charfile.load(paths.default_character())
        rig_values = full_rig_values(rig)
        result["rig"] = rig.name
        result["rig_vertices"] = rig.n_vertices
        result["rig_parameters"] = len(rig.parameters)
        result["rig_deformators"] = sum(len(p.deformators) for p in rig.parameters)
        result["rig_ms"] = round(median_ms(lambda: rig.evaluate(rig_values), 100), 4)
    except Exception as exc:  # the synthetic figures stand on their own
        result["rig_error"] = str(exc)
    if not as_json:
        print(f"mesh: {result['vertices']} vertices, {result['deformators']} deformators "
              f"of mixed types, each on 5 % of the vertices, all active")
        print(f"  olga (sparse influences)   {olga_ms:9.3f} ms")
        print(f"  olga, copied to (n, 3)     {olga3_ms:9.3f} ms")
        print(f"  dense (every vertex)       {dense_ms:9.3f} ms   {result['dense_over_olga']:6.1f}x olga"
              "   (target >= 10x)")
        print(f"  memory floor (numpy copy)  {floor_ms:9.3f} ms   olga = {result['olga_over_floor']:.2f}x floor"
              f"   (target <= 3x; {nbytes / 1e6:.1f} MB)")
        if "rig_ms" in result:
            print(f"full rig of {result['rig']}: {result['rig_vertices']} vertices, "
                  f"{result['rig_parameters']} parameters, {result['rig_deformators']} deformators, "
                  f"all active: {result['rig_ms']:.3f} ms   (target <= 1 ms)")
    return result
