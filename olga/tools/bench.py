"""``olga bench deform|render|speech|export|long|serve|scale|batch [--json]``: benchmarks that print figures and ratios
measured side by side in one run."""

from __future__ import annotations

import importlib
import inspect
import json

from olga.errors import OlgaError

BENCHES = {
    "batch": "olga.batch.bench",
    "deform": "olga.tools.bench_deform",
    "export": "olga.tools.bench_export",
    "long": "olga.speech.bench_long",
    "render": "olga.render.bench",
    "speech": "olga.speech.bench",
    "serve": "olga.server.bench",
    "scale": "olga.tools.bench_scale",
}


def configure(parser) -> None:
    parser.add_argument("which", choices=sorted(BENCHES), help="what to measure")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    parser.add_argument("--character", default=None, metavar="FILE",
                        help="the character to measure (render, export, scale; default Olga)")


def main(args) -> int:
    module = importlib.import_module(BENCHES[args.which])
    options = {}
    if args.character is not None:
        if "character" not in inspect.signature(module.run).parameters:
            takes = sorted(n for n, m in BENCHES.items() if "character" in inspect.signature(
                importlib.import_module(m).run).parameters)
            raise OlgaError(f"{args.which} measures its own mesh: --character goes "
                            f"with {', '.join(takes)}")
        from olga import charfile

        options["character"] = charfile.load(args.character)
    result = module.run(as_json=args.json, **options)
    if args.json:
        print(json.dumps(result, indent=2))
    return 0
