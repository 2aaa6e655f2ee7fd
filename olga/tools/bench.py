"""``olga bench deform|render|speech|export|long|serve|scale|batch [--json]``: benchmarks that print figures and ratios
measured side by side in one run."""

from __future__ import annotations

import importlib
import json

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


def main(args) -> int:
    module = importlib.import_module(BENCHES[args.which])
    result = module.run(as_json=args.json)
    if args.json:
        print(json.dumps(result, indent=2))
    return 0
