"""``olga check [FILE ...] [--json]``: validate character files and print a summary of each.

With no FILE, every character shipped with Olga (``olga.paths.CHARACTERS``) is checked.  A bare
name that is not a file here (``olga check human.glb``) is looked up among the shipped ones.
"""

from __future__ import annotations

import json
from pathlib import Path

from olga.errors import OlgaError


def configure(parser) -> None:
    parser.add_argument("file", nargs="*", help="character files (.glb); none: the shipped ones")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")


def resolve(name: str) -> Path:
    from olga import paths

    path = Path(name).expanduser()
    if not path.exists() and path.parent == Path(".") and (paths.CHARACTERS / path.name).exists():
        return paths.CHARACTERS / path.name
    return path


def main(args) -> int:
    from olga import paths

    files = [resolve(f) for f in args.file]
    if not files:
        files = sorted(paths.CHARACTERS.glob("*.glb"))
        if not files:
            raise OlgaError(f"no character files in {paths.CHARACTERS}")
    summaries = [check_one(path, args.json) for path in files]
    if args.json:
        print(json.dumps(summaries[0] if len(args.file) == 1 else summaries, indent=2))
    return 0


def check_one(path: Path, as_json: bool) -> dict:
    from olga import charfile

    character = charfile.load(path)
    summary = character.summary()
    if not as_json:
        print_summary(path, summary)
    return summary


def print_summary(file, summary: dict) -> None:
    print(f"{file}: valid Olga character {summary['name']!r}")
    sx, sy, sz = summary["size_mm"]
    print(f"  {summary['vertices']} vertices, {summary['triangles']} triangles, "
          f"size {sx:g} x {sy:g} x {sz:g} mm")
    print(f"  parts ({len(summary['parts'])}): "
          + ", ".join(f"{p['name']} ({p['triangles']})" for p in summary["parts"]))
    if summary["landmarks"]:
        print(f"  landmarks ({len(summary['landmarks'])}): " + ", ".join(summary["landmarks"]))
    if summary["joints"]:
        print(f"  joints ({len(summary['joints'])}): "
              + ", ".join(j["name"] + (f" <- {j['parent']}" if j["parent"] else "")
                          for j in summary["joints"]))
    print(f"  parameters ({len(summary['parameters'])}):")
    for p in summary["parameters"]:
        print(f"    {p['name']:<28} {p['group']:<7} [{p['min']:g}, {p['max']:g}] {p['unit']:<3} "
              f"neutral {p['neutral']:g}")
        for d in p["deformators"]:
            label = f" {d['name']!r}" if "name" in d else ""
            print(f"      {d['type']:<11} {d['mode']:<6} {d['influence']:>6} vertices{label}")
    return 0
