"""``olga send``: one request to a running ``olga serve`` (see :mod:`olga.server.cli`)."""

from olga.server.cli import configure_send as configure
from olga.server.cli import main_send as main

__all__ = ["configure", "main"]
