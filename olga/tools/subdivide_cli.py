"""``olga subdivide IN.glb -o OUT.glb (--times N | --vertices N) [--parts a,b] [--flat]``:
a denser character with the same rig (:mod:`olga.subdivide`)."""

from __future__ import annotations

from pathlib import Path

from olga.errors import OlgaError


def configure(parser) -> None:
    parser.add_argument("character", help="the character file to subdivide (.glb)")
    parser.add_argument("-o", "--output", required=True, help="the character file to write (.glb)")
    how = parser.add_mutually_exclusive_group()
    how.add_argument("--times", type=int, default=None,
                     help="rounds of subdivision (each makes about 4x the vertices; default 1)")
    how.add_argument("--vertices", type=int, default=None,
                     help="at least this many vertices: whole rounds, then the biggest parts once "
                          "more")
    parser.add_argument("--parts", default=None,
                        help="only these parts, comma-separated (with --times)")
    parser.add_argument("--flat", action="store_true",
                        help="midpoints on the flat triangles (default: on the smooth surface "
                             "the normals describe)")


def main(args) -> int:
    from olga import charfile
    from olga.fileio import check_output
    from olga.subdivide import at_least, subdivided

    check_output(args.output, (".glb",))
    if args.parts is not None and args.vertices is not None:
        raise OlgaError("olga subdivide: --parts goes with --times, not --vertices")
    character = charfile.load(args.character)
    try:
        if args.vertices is not None:
            dense, how = at_least(character, args.vertices)
        else:
            times = 1 if args.times is None else args.times
            parts = None if args.parts is None else [p.strip() for p in args.parts.split(",")
                                                     if p.strip()]
            dense = subdivided(character, times, parts=parts, smooth=not args.flat)
            how = f"{character.n_vertices} vertices subdivided {times} time(s)" + (
                f" in {len(parts)} part(s)" if parts else "")
    except ValueError as exc:
        raise OlgaError(f"{args.character}: {exc}") from None
    charfile.save(dense, Path(args.output))
    print(f"wrote {args.output}: {dense.n_vertices} vertices, {len(dense.triangles)} triangles, "
          f"{len(dense.parameters)} parameters ({how})")
    return 0
