"""``olga import MESH -o CHARACTER.glb``: any static mesh becomes a character file."""

from __future__ import annotations

from pathlib import Path


def configure(parser) -> None:
    parser.add_argument("mesh", help="OBJ, PLY, STL, OFF, glTF/GLB, ... (anything trimesh reads)")
    parser.add_argument("-o", "--output", required=True, help="the character file to write (.glb)")
    parser.add_argument("--scale", type=float, default=None,
                        help="factor to millimetres (default: 1000 for glTF, which is in metres; "
                             "1 otherwise)")
    parser.add_argument("--name", default=None, help="the character's name (default: file name)")


def main(args) -> int:
    from olga import charfile
    from olga.fileio import check_output
    from olga.importer import check_scale, import_mesh

    # refused before the (possibly long) import: a bad scale, an output that cannot be written
    scale = check_scale(args.scale) if args.scale is not None else None
    check_output(args.output, (".glb",))
    character, report = import_mesh(args.mesh, scale=scale, name=args.name)
    charfile.save(character, Path(args.output))
    for line in report.lines():
        print(line)
    print(f"wrote {args.output}")
    return 0
