"""``olga pose FILE --set NAME=VALUE ... -o OUT.obj|.ply|.glb [--landmarks]``."""

from __future__ import annotations

import json
from pathlib import Path

from olga.errors import OlgaError, ParameterError


def configure(parser) -> None:
    parser.add_argument("file", help="a character file (.glb)")
    parser.add_argument("--set", dest="values", action="append", default=[], metavar="NAME=VALUE",
                        help="a parameter value (repeatable)")
    parser.add_argument("-o", "--output", help="write the posed mesh: .obj, .ply, .stl or .glb")
    parser.add_argument("--landmarks", action="store_true",
                        help="print the posed landmark positions as JSON")


def parse_values(items: list[str]) -> dict[str, float]:
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise ParameterError(f"--set {item!r}: expected NAME=VALUE")
        try:
            out[name] = float(value)
        except ValueError:
            raise ParameterError(f"--set {item!r}: {value!r} is not a number") from None
    return out


def main(args) -> int:
    import numpy as np

    from olga import charfile
    from olga.fileio import atomic_write

    character = charfile.load(args.file)
    values = parse_values(args.values)
    vertices = character.evaluate(values)
    if not args.output and not args.landmarks:
        raise OlgaError("nothing to do: give -o OUT and/or --landmarks")
    if args.output:
        out = Path(args.output)
        suffix = out.suffix.lower()
        if suffix == ".glb":
            posed = charfile.from_gltf(out, *charfile.to_gltf(character))  # a copy
            posed.rest_vertices = np.ascontiguousarray(vertices)
            posed.parameters = []
            posed.joints = []
            posed._by_name = {}
            charfile.save(posed, out)
        elif suffix in (".obj", ".ply", ".stl"):
            import trimesh

            mesh = trimesh.Trimesh(vertices, character.triangles, process=False)
            data = mesh.export(file_type=suffix[1:])
            atomic_write(out, data.encode() if isinstance(data, str) else bytes(data))
        else:
            raise OlgaError(f"{out}: unknown mesh format {suffix!r}; use .obj, .ply, .stl or .glb")
        print(f"wrote {out}")
    if args.landmarks:
        print(json.dumps(character.landmark_positions(vertices), indent=2))
    return 0
