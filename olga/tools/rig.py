"""``olga rig MESH -o face.glb [--landmarks L.json]``: rig a static head mesh with the standard
parameter set, a mouth inside and the checks (docs/rigging.md)."""

from __future__ import annotations

from pathlib import Path


def configure(parser) -> None:
    parser.add_argument("mesh", help="a mesh (OBJ, PLY, STL, OFF, glTF/GLB, ...) looking along +Z, "
                                     "+Y up")
    parser.add_argument("-o", "--output", required=True, help="the character file to write (.glb)")
    parser.add_argument("--landmarks", help="JSON file of landmarks in mm (they win over the "
                                            "automatic ones)")
    parser.add_argument("--scale", type=float, help="factor from the mesh's units to mm "
                                                    "(default: guessed from the head's width)")
    parser.add_argument("--name", help="character name (default: the mesh file's name)")
    parser.add_argument("--sheet", help="also write a contact sheet PNG of every parameter at "
                                        "its extremes")
    parser.add_argument("--write-landmarks", metavar="JSON",
                        help="write the landmarks used (given and found) to this file")


def main(args) -> int:
    import numpy as np

    from olga.errors import OlgaError
    from olga.importer import import_guessing_scale
    from olga.rig import checks
    from olga.rig import landmarks as lmk
    from olga.rig.rigger import rig

    scale = args.scale
    if scale is not None and not (np.isfinite(scale) and scale > 0):
        raise OlgaError(f"--scale {scale}: expected a positive number")
    character, imp = import_guessing_scale(args.mesh, scale=scale,
                                           name=args.name or Path(args.mesh).stem)
    for line in imp.lines():
        print(line)
    given = lmk.read(args.landmarks, character.rest_vertices) if args.landmarks else {}
    rigged, report = rig(character, given, name=args.name or Path(args.mesh).stem)
    for line in report.lines():
        print(line)
    rigged.save(args.output)
    print(f"wrote {args.output}: {rigged.n_vertices} vertices, {len(rigged.parameters)} parameters")
    if args.write_landmarks:
        lmk.write(args.write_landmarks, report.landmarks)
        print(f"wrote {args.write_landmarks}")
    return checks.check_and_print(rigged, args.sheet)
