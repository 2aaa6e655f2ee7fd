"""``olga check FILE [--json]``: validate a character file and print a summary."""

from __future__ import annotations

import json


def configure(parser) -> None:
    parser.add_argument("file", help="a character file (.glb)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--rig", action="store_true",
                        help="also run the rig checks (lip closure at every jaw, no interpenetration, "
                             "each parameter in its region; docs/rigging.md)")
    parser.add_argument("--sheet", help="with --rig: write a contact sheet PNG of every parameter "
                                        "at its extremes")


def main(args) -> int:
    from olga import charfile

    character = charfile.load(args.file)
    summary = character.summary()
    if args.json:
        print(json.dumps(summary, indent=2))
        return _rig_checks(character, args)
    print(f"{args.file}: valid Olga character {summary['name']!r}")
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
    return _rig_checks(character, args)


def _rig_checks(character, args) -> int:
    if not getattr(args, "rig", False):
        return 0
    from olga.rig import checks

    result = checks.run(character)
    print(checks.report(result))
    if args.sheet:
        checks.contact_sheet(character, args.sheet)
        print(f"wrote {args.sheet}")
    return 0 if all(c.ok for c in result) else 1
