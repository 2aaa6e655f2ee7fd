"""Build a dense Olga (>= 100,000 vertices) for the scale benchmarks: ``out/olga-dense.glb``.

The committed ``characters/olga.glb`` is subdivided at its edge midpoints
(:func:`olga.subdivide.subdivided`) as many times as it takes to reach ``--vertices``; the rig
comes along (weights interpolated), so the dense Olga speaks and gestures like the small one
and looks the same.  The file (about 4x the vertices per round) is not committed: it is made
when needed, e.g. before ``olga bench render --character out/olga-dense.glb``.

    python characters/build_olga_dense.py [--vertices 100000] [-o out/olga-dense.glb]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE.parent / "out" / "olga-dense.glb"


def main(argv=None) -> int:
    from olga import charfile
    from olga.subdivide import at_least

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vertices", type=int, default=100_000,
                        help="at least this many vertices (default 100000)")
    parser.add_argument("--source", default=str(HERE / "olga.glb"))
    parser.add_argument("-o", "--output", default=str(DEFAULT_OUT))
    args = parser.parse_args(argv)
    if not 0 < args.vertices <= 4_000_000:
        parser.error(f"--vertices {args.vertices}: give 1 .. 4000000")
    t0 = time.perf_counter()
    small = charfile.load(args.source)
    dense, how = at_least(small, args.vertices)
    dense = dense.replace(name=f"{small.name}-dense")
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    dense.save(out)
    print(f"wrote {out}: {dense.n_vertices} vertices, {len(dense.triangles)} triangles, "
          f"{len(dense.parameters)} parameters ({how}; "
          f"{time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
