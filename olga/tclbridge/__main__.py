"""``python -m olga.tclbridge [--write-docs]``: print or regenerate docs/tcl-commands.md."""

import sys

from olga.tclbridge.docs import _main

sys.exit(_main())
