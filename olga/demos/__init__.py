"""``olga demo NAME``: applications built on Olga's public Tcl commands (examples to copy)."""
