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
    from olga.importer import import_mesh

    character, report = import_mesh(args.mesh, scale=args.scale, name=args.name)
    charfile.save(character, Path(args.output))
    for line in report.lines():
        print(line)
    print(f"wrote {args.output}")
    return 0
