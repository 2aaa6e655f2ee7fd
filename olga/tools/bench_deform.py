"""Deformation benchmark.

(a) olga: a 100,000-vertex mesh with 40 deformators of mixed types, each on 5 % of the
vertices, all active; (b) the dense scheme, where every parameter modifies every vertex (zero
weights elsewhere); (c) the memory floor: a plain numpy copy of the bytes olga's evaluation must
read and write.  Also the full rig of the default character (Olga) with every parameter active.
All measured side by side in the same run (each round times every path in turn, so they see
the same load): the reference path (`deform.apply` per deformator in the file order), the
evaluation plan (:mod:`olga.deformplan`, what ``Character.evaluate`` runs); medians, the
fastest tenth, and the process's CPU time (on a busy machine the wall-clock figures include the
time spent waiting for a core).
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
        axis = (0.0, 0.0, 1.0) if kind == "rotation" else None
        pivot = PointRef.at(centre + (40.0, 0.0, 0.0)) if kind in ("rotation", "scaling") else None
        d = Deformator(kind, idx, w, pivot=pivot, prototype=PointRef(vertex=proto), target=target,
                       axis=axis)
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


def side_by_side(fns: dict, rounds: int, every: dict | None = None) -> dict:
    """Time every function of ``fns`` in turn, ``rounds`` times (so each sees the same load);
    ``every[name] = k`` times that one only every k-th round.  Returns ``{name: {"ms": median
    wall-clock ms, "p10_ms": fastest tenth, "cpu_ms": median CPU time of the process}}``.  On a
    busy machine the CPU time is what the wall-clock figure would be with the cores to
    ourselves (the process is not counted while it waits for a core)."""
    every = every or {}
    for fn in fns.values():
        fn()
    wall: dict[str, list[float]] = {name: [] for name in fns}
    cpu: dict[str, list[float]] = {name: [] for name in fns}
    for r in range(rounds):
        for name, fn in fns.items():
            if r % every.get(name, 1):
                continue
            c = time.process_time()
            t = time.perf_counter()
            fn()
            wall[name].append(time.perf_counter() - t)
            cpu[name].append(time.process_time() - c)
    return {name: {"ms": 1000.0 * float(np.median(wall[name])),
                   "p10_ms": 1000.0 * float(np.percentile(wall[name], 10)),
                   "cpu_ms": 1000.0 * float(np.median(cpu[name]))} for name in fns}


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
    import os

    from olga.deformplan import Plan

    c = bench_character()
    values = {p.name: 80.0 for p in c.parameters}
    deformators = [d for p in c.parameters for d in p.deformators]
    activations = [d.activation(80.0) for d in deformators]
    t0 = time.perf_counter()
    plan = Plan(c.rest_vertices, deformators)
    plan_s = time.perf_counter() - t0
    dense = densify(c)
    nbytes = floor_bytes(c)
    src = np.ones(nbytes // 4, np.float32)
    dst = np.empty_like(src)
    fns = {
        "reference": lambda: c.evaluate_reference(values),
        "numpy": lambda: plan.evaluate(activations),
        "olga_xyz": lambda: c.evaluate(values),
        "floor": lambda: np.copyto(dst, src),
        "dense": lambda: dense_evaluate(c.rest_vertices, dense, 0.8),
    }
    load_before = os.getloadavg()[0]
    ms = side_by_side(fns, 50, every={"dense": 7})
    load_after = os.getloadavg()[0]

    def ratio(a, b, key="ms"):
        return round(ms[a][key] / ms[b][key], 2)

    result = {
        "vertices": c.n_vertices,
        "deformators": len(deformators),
        "influence_share": 0.05,
        "olga_ms": round(ms["numpy"]["ms"], 4),
        "olga_xyz_ms": round(ms["olga_xyz"]["ms"], 4),
        "reference_ms": round(ms["reference"]["ms"], 4),
        "numpy_plan_ms": round(ms["numpy"]["ms"], 4),
        "dense_ms": round(ms["dense"]["ms"], 4),
        "floor_ms": round(ms["floor"]["ms"], 4),
        "floor_bytes": nbytes,
        "dense_over_olga": ratio("dense", "numpy"),
        "olga_over_floor": ratio("numpy", "floor"),
        "numpy_over_floor": ratio("numpy", "floor"),
        "reference_over_floor": ratio("reference", "floor"),
        "reference_over_olga": ratio("reference", "numpy"),
        "reference_over_numpy": ratio("reference", "numpy"),
        "cpu": {
            "ms": {name: round(v["cpu_ms"], 4) for name, v in ms.items()},
            "olga_over_floor": ratio("numpy", "floor", "cpu_ms"),
            "numpy_over_floor": ratio("numpy", "floor", "cpu_ms"),
            "reference_over_floor": ratio("reference", "floor", "cpu_ms"),
            "dense_over_olga": ratio("dense", "numpy", "cpu_ms"),
            "reference_over_numpy": ratio("reference", "numpy", "cpu_ms"),
        },
        "p10_ms": {name: round(v["p10_ms"], 4) for name, v in ms.items()},
        "plan": {**plan.stats(), "build_s": round(plan_s, 3)},
        "load_average": [round(load_before, 2), round(load_after, 2)],
        "cores": os.cpu_count(),
    }
    try:
        from olga import charfile, paths

        rig = charfile.load(paths.default_character())
        rig_values = rig.check_values(full_rig_values(rig))
        rig_defs = [d for p in rig.parameters for d in p.deformators]
        rig_acts = [d.activation(rig_values[p.name]) for p in rig.parameters for d in p.deformators]
        rig_plan = Plan(rig.rest_vertices, rig_defs)
        rig_fns = {"reference": lambda: rig.evaluate_reference(rig_values),
                   "numpy": lambda: rig_plan.evaluate(rig_acts)}
        rig_ms = side_by_side(rig_fns, 60)
        result["rig"] = rig.name
        result["rig_vertices"] = rig.n_vertices
        result["rig_parameters"] = len(rig.parameters)
        result["rig_deformators"] = len(rig_defs)
        result["rig_ms"] = round(rig_ms["numpy"]["ms"], 4)
        result["rig_reference_ms"] = round(rig_ms["reference"]["ms"], 4)
        result["rig_cpu_ms"] = {name: round(v["cpu_ms"], 4) for name, v in rig_ms.items()}
    except Exception as exc:  # the synthetic figures stand on their own
        result["rig_error"] = str(exc)
    if not as_json:
        _print(result, ms, nbytes)
    return result


def _print(r: dict, ms: dict, nbytes: int) -> None:
    print(f"mesh: {r['vertices']} vertices, {r['deformators']} deformators of mixed types, "
          f"each on 5 % of the vertices, all active; every path timed in turn in each round")
    print(f"  {'':<36}{'wall ms':>9} {'(p10)':>9} {'CPU ms':>9}   x floor (wall / CPU)")
    floor = ms["floor"]
    labels = {"reference": "reference (deform.apply, file order)", "numpy": "olga (evaluation plan)",
"olga_xyz": "olga, copied to (n, 3)",
              "dense": "dense (every vertex)", "floor": "memory floor (numpy copy)"}
    for name, label in labels.items():
        if name not in ms:
            continue
        v = ms[name]
        print(f"  {label:<36}{v['ms']:9.3f} {v['p10_ms']:9.3f} {v['cpu_ms']:9.3f}   "
              f"{v['ms'] / floor['ms']:6.2f} / {v['cpu_ms'] / floor['cpu_ms']:6.2f}")
    c = r["cpu"]
    print(f"  olga (plan): {r['olga_over_floor']:.2f}x floor wall, {c['olga_over_floor']:.2f}x "
          f"CPU (target <= 3x; floor = {nbytes / 1e6:.1f} MB read + written); dense = "
          f"{r['dense_over_olga']:.1f}x / {c['dense_over_olga']:.1f}x olga (target >= 10x)")
    print(f"  plan vs reference: {r['reference_over_numpy']:.2f}x faster wall, "
          f"{c['reference_over_numpy']:.2f}x CPU")
    st = r["plan"]
    print(f"  plan: {st['runs_mean']:.2f} runs per deformator (max {st['runs_max']}), "
          f"{100 * st['padding']:.2f} % padding rows, {st['gathered']} gathered; built in "
          f"{st['build_s']:.2f} s")
    if "rig_ms" in r:
        cpu = r["rig_cpu_ms"]
        paths = ", ".join(f"{k} {v:.3f}" for k, v in cpu.items())
        print(f"full rig of {r['rig']}: {r['rig_vertices']} vertices, {r['rig_parameters']} "
              f"parameters, {r['rig_deformators']} deformators, all active: reference "
              f"{r['rig_reference_ms']:.3f} ms, plan {r['rig_ms']:.3f} ms wall; CPU ms: "
              f"{paths}   (target <= 1 ms)")
    print(f"  load average {r['load_average'][0]:.2f} -> {r['load_average'][1]:.2f} on "
          f"{r['cores']} cores")
