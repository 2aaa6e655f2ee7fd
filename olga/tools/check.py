"""``olga check [FILE ...] [--json] [--rig [--sheet PNG]]``: validate character files and print a
summary of each.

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
    parser.add_argument("--rig", action="store_true",
                        help="also run the rig checks (lip closure at every jaw, no interpenetration, "
                             "each parameter in its region; docs/rigging.md)")
    parser.add_argument("--sheet", help="with --rig: write a contact sheet PNG of every parameter "
                                        "at its extremes")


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
    if getattr(args, "sheet", None) and len(files) != 1:
        raise OlgaError("--sheet writes one contact sheet: give one FILE")
    status, summaries = 0, []
    for path in files:
        summary, code = check_one(path, args)
        summaries.append(summary)
        status = max(status, code)
    if args.json and len(args.file) != 1:
        print(json.dumps(summaries, indent=2))
    return status


def check_one(path: Path, args) -> tuple[dict, int]:
    from olga import charfile

    character = charfile.load(path)
    summary = character.summary()
    if args.json:
        if len(args.file) == 1:
            print(json.dumps(summary, indent=2))
    else:
        print_summary(path, summary)
    return summary, _rig_checks(character, args)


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


def _rig_checks(character, args) -> int:
    if not getattr(args, "rig", False):
        return 0
    from olga.rig import checks

    return checks.check_and_print(character, args.sheet)
