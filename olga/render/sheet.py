"""Contact sheets: tiles and their labels laid out on one picture.  GL-free (Pillow only).

Used by ``characters/contact_sheet.py`` (a table: one row per parameter), ``characters/
viseme_sheet.py`` and ``tcl/examples/gesture_sheet.py`` (grids of labelled tiles).  The tiles
are rendered elsewhere (the offscreen renderer); here they are only placed and captioned.

Tiles are ``(h, w, 3) uint8`` arrays or Pillow images; sizes in pixels; colours RGB tuples.
Labels are a string or a sequence of lines (the first one in the larger font).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np

INK = (30, 30, 40)
GREY = (90, 90, 90)
PAPER = (250, 250, 252)
FONTS = ("DejaVuSans.ttf", "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf")


@lru_cache(maxsize=16)
def font(size: int):
    """DejaVu Sans at ``size`` px if it is installed, else Pillow's default font."""
    from PIL import ImageFont

    for name in FONTS:
        try:
            return ImageFont.truetype(name, size)
        except OSError:
            continue
    return ImageFont.load_default()


def image(tile):
    """A Pillow RGB image of ``tile`` (an ``(h, w, 3) uint8`` array or an image)."""
    from PIL import Image

    if isinstance(tile, np.ndarray):
        return Image.fromarray(np.ascontiguousarray(tile[..., :3]))
    return tile.convert("RGB")


def lines_of(label) -> list[str]:
    return [label] if isinstance(label, str) else list(label)


def caption(draw, xy, text: str, size: int = 12, fill=(0, 0, 0), background=(255, 255, 255)):
    """``text`` at ``xy`` on a small box of ``background`` (legible on any tile); returns the
    box ``(x0, y0, x1, y1)``."""
    f = font(size)
    box = draw.textbbox(xy, text, font=f)
    box = (box[0] - 3, box[1] - 2, box[2] + 3, box[3] + 2)
    draw.rectangle(box, fill=background)
    draw.text(xy, text, fill=fill, font=f)
    return box


def write_lines(draw, xy, lines: Sequence[str], size: int = 16, small: int | None = None,
                fill=INK, fill_small=GREY, spacing: int = 4) -> int:
    """The first line at ``size`` px, the others at ``small`` px (default ``size - 4``) and in
    ``fill_small``, one under the other from ``xy``; returns the y below the last line."""
    x, y = xy
    small = size - 4 if small is None else small
    for k, text in enumerate(lines):
        s = size if k == 0 else small
        draw.text((x, y), text, fill=fill if k == 0 else fill_small, font=font(s))
        y += s + spacing
    return y


def side_by_side(images: Sequence, gap: int = 2, background=(255, 255, 255)):
    """``images`` next to each other, top-aligned, ``gap`` px of ``background`` between them."""
    from PIL import Image

    images = [image(i) for i in images]
    w = sum(i.size[0] for i in images) + gap * (len(images) - 1)
    out = Image.new("RGB", (w, max(i.size[1] for i in images)), background)
    x = 0
    for i in images:
        out.paste(i, (x, 0))
        x += i.size[0] + gap
    return out


def grid(tiles: Sequence, labels: Sequence, columns: int, *, title: str | None = None,
         label_size: int = 16, label_lines: int | None = None, background=PAPER,
         gap: int = 0, title_size: int = 18):
    """Tiles (all the size of the first) in rows of ``columns``, each under its label (one or
    more lines, see :func:`write_lines`), under an optional ``title``.  Returns the image."""
    from PIL import Image, ImageDraw

    tiles = [image(t) for t in tiles]
    if len(labels) != len(tiles):
        raise ValueError(f"{len(tiles)} tiles but {len(labels)} labels")
    w, h = tiles[0].size
    n_lines = label_lines or max(len(lines_of(t)) for t in labels)
    label_h = 10 + label_size + (n_lines - 1) * (label_size - 4 + 4)
    top = title_size + 16 if title else 0
    rows = -(-len(tiles) // columns)
    cell_w, cell_h = w + gap, h + label_h + gap
    out = Image.new("RGB", (columns * cell_w - gap, top + rows * cell_h - gap), background)
    draw = ImageDraw.Draw(out)
    if title:
        draw.text((8, 8), title, fill=INK, font=font(title_size))
    for i, (tile, label) in enumerate(zip(tiles, labels, strict=True)):
        r, c = divmod(i, columns)
        x, y = c * cell_w, top + r * cell_h
        write_lines(draw, (x + 8, y + 4), lines_of(label), size=label_size)
        out.paste(tile, (x, y + label_h))
    return out


def table(rows: Sequence, *, header_width: int, title: str | None = None, row_gap: int = 4,
          header_size: int = 15, caption_size: int = 12, title_size: int = 18,
          background=(255, 255, 255)):
    """One row per entry of ``rows``: ``(header, [(tile, caption), ...])``; the header (lines,
    see :func:`write_lines`) in a column ``header_width`` px wide, then the tiles (all the size
    of the first) with their captions in their top-left corner.  Returns the image."""
    from PIL import Image, ImageDraw

    rows = [(lines_of(header), [(image(t), c) for t, c in cells]) for header, cells in rows]
    w, h = rows[0][1][0][0].size
    columns = max(len(cells) for _, cells in rows)
    top = title_size + 16 if title else 0
    out = Image.new("RGB", (header_width + columns * w, top + len(rows) * (h + row_gap)),
                    background)
    draw = ImageDraw.Draw(out)
    if title:
        draw.text((8, 8), title, fill=(0, 0, 0), font=font(title_size))
    for r, (header, cells) in enumerate(rows):
        y = top + r * (h + row_gap)
        write_lines(draw, (8, y + 8), header, size=header_size, small=caption_size,
                    fill=(0, 0, 0), spacing=6)
        for c, (tile, text) in enumerate(cells):
            x = header_width + c * w
            out.paste(tile, (x, y))
            if text:
                caption(draw, (x + 6, y + 4), text, size=caption_size)
    return out
