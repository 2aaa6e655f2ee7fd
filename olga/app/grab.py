"""The window as the X screen shows it: what a screenshot of the application holds."""

from __future__ import annotations

from pathlib import Path


def window_image(root):
    """The Tk toplevel ``root`` as it is on the X screen, a PIL image (after Tk's pending
    geometry and redraws)."""
    import os

    from PIL import ImageGrab

    root.update_idletasks()
    x, y = root.winfo_rootx(), root.winfo_rooty()
    return ImageGrab.grab(bbox=(x, y, x + root.winfo_width(), y + root.winfo_height()),
                          xdisplay=os.environ.get("DISPLAY"))


def save_window_png(root, path) -> Path:
    """:func:`window_image` saved as a PNG file, atomically."""
    from olga.fileio import write_png

    return write_png(path, window_image(root))
