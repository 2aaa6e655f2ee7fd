"""``olga demo microwave``: the microwave-oven dialogue system (docs/demo-microwave.md)."""

from __future__ import annotations


def configure(parser) -> None:
    from olga.demos.microwave import app

    sub = parser.add_subparsers(dest="demo", metavar="DEMO", required=True)
    p = sub.add_parser("microwave", help="ask Olga about microwave ovens (spoken or typed)")
    app.configure(p)


def main(args) -> int:
    from olga.demos.microwave import app

    return app.main(args)
