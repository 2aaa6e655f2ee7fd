"""GL-free arrays the renderer uploads: draw ranges, colours, markers; image helpers.

Nothing here imports OpenGL.  Colours are linear RGBA floats in [0, 1] (glTF
``baseColorFactor``); images are ``(h, w, 3) uint8`` sRGB, top row first.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from olga.errors import OlgaError


@dataclass(frozen=True)
class DrawRange:
    """One part as the renderer draws it: ``count`` triangles from triangle ``first``."""

    name: str
    first: int
    count: int
    color: tuple[float, float, float, float]
    two_sided: bool
    roughness: float
    outline: bool


SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast", "software", "swiftshader")


def animation_samples(gl_renderer: str) -> int:
    """Multisampling for animation frames on the GL renderer named ``gl_renderer``: 4 on
    hardware, none on software rasterisers (llvmpipe), where 4x costs about as much as the
    rest of the frame.  Still frames and exported images always use 4x."""
    name = gl_renderer.lower()
    return 0 if any(s in name for s in SOFTWARE_RENDERERS) else 4


def draw_ranges(character) -> list[DrawRange]:
    """The parts of ``character`` as draw ranges, checked against its triangle count.

    Two-sided parts (lips, inside of the mouth) get no outline: an inverted hull of an open
    surface would draw a dark rim inside the mouth.
    """
    m = len(character.triangles)
    out = []
    for part in character.parts:
        first, count = int(part.first), int(part.count)
        if first < 0 or count < 0 or first + count > m:
            raise OlgaError(
                f"part {part.name!r} of the character covers triangles {first}..{first + count - 1}"
                f" but the mesh has {m} triangles"
            )
        color = tuple(float(c) for c in part.color)
        if len(color) == 3:
            color = (*color, 1.0)
        two_sided = bool(getattr(part, "two_sided", False))
        out.append(
            DrawRange(
                name=part.name, first=first, count=count, color=color, two_sided=two_sided,
                roughness=float(getattr(part, "roughness", 0.6)), outline=not two_sided,
            )
        )
    if not out and m:  # a mesh without parts is drawn as one grey part
        out.append(DrawRange("mesh", 0, m, (0.7, 0.7, 0.7, 1.0), False, 0.6, True))
    return out


def vertex_color_array(character) -> np.ndarray:
    """Per-vertex linear colours ``(n, 4) float32`` (white where the character has none)."""
    n = len(character.rest_vertices)
    colors = getattr(character, "vertex_colors", None)
    if colors is None:
        return np.ones((n, 4), dtype=np.float32)
    colors = np.asarray(colors, dtype=np.float32)
    if colors.shape == (n, 3):
        colors = np.c_[colors, np.ones(n, dtype=np.float32)]
    if colors.shape != (n, 4):
        raise OlgaError(f"vertex colours have shape {colors.shape}, expected ({n}, 4)")
    return np.ascontiguousarray(colors)


def checked_vertices(array, n: int, what: str = "vertices") -> np.ndarray:
    """``array`` as a contiguous ``(n, 3) float32`` array, or an OlgaError naming the shape."""
    a = np.asarray(array)
    if a.shape != (n, 3):
        raise OlgaError(f"{what} have shape {a.shape}, expected ({n}, 3)")
    return np.ascontiguousarray(a, dtype=np.float32)


def overlay_array(rgba, n: int) -> np.ndarray:
    """Overlay colours ``(n, 4) float32``; alpha is how much the overlay hides the material.
    ``rgba`` may be ``(n, 4)``, ``(n, 3)`` (alpha 1) or ``(n,)`` weights shown as a heat map."""
    a = np.asarray(rgba, dtype=np.float32)
    if a.shape == (n,):
        return heat_colors(a)
    if a.shape == (n, 3):
        a = np.c_[a, np.ones(n, dtype=np.float32)]
    if a.shape != (n, 4):
        raise OlgaError(f"overlay colours have shape {a.shape}, expected ({n}, 4), ({n}, 3) or ({n},)")
    return np.ascontiguousarray(a)


def heat_colors(weights: np.ndarray) -> np.ndarray:
    """Influence weights ``(n,)`` in [0, 1] as overlay colours ``(n, 4) float32``: zero is
    transparent, small weights blue, large weights red (linear colours)."""
    w = np.clip(np.asarray(weights, dtype=np.float32), 0.0, 1.0)
    stops = np.array(
        [[0.02, 0.08, 0.60], [0.00, 0.55, 0.75], [0.15, 0.70, 0.10], [0.95, 0.75, 0.02],
         [0.85, 0.05, 0.02]], dtype=np.float32,
    )
    x = w * (len(stops) - 1)
    i = np.minimum(x.astype(np.int64), len(stops) - 2)
    t = (x - i)[:, None]
    rgb = stops[i] * (1.0 - t) + stops[i + 1] * t
    alpha = np.where(w > 0.0, 0.85, 0.0).astype(np.float32)
    return np.ascontiguousarray(np.c_[rgb, alpha], dtype=np.float32)


def marker_array(markers) -> np.ndarray:
    """Markers ``[(xyz, rgba, size_px), ...]`` as ``(k, 8) float32`` rows
    ``x y z r g b a size``; rgb may omit alpha."""
    rows = []
    for i, marker in enumerate(markers or ()):
        try:
            xyz, rgba, size = marker
            xyz = [float(c) for c in xyz]
            rgba = [float(c) for c in rgba]
            if len(rgba) == 3:
                rgba.append(1.0)
            if len(xyz) != 3 or len(rgba) != 4:
                raise ValueError
            rows.append([*xyz, *rgba, float(size)])
        except (TypeError, ValueError):
            raise OlgaError(
                f"marker {i} is {marker!r}: expected ((x, y, z), (r, g, b[, a]), size_px)"
            ) from None
    return np.array(rows, dtype=np.float32).reshape(-1, 8)


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """Linear values in [0, 1] to sRGB-encoded values in [0, 1] (same shape, float64)."""
    c = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


def save_png(image: np.ndarray, path) -> None:
    """Write an ``(h, w, 3|4) uint8`` image (top row first) as PNG."""
    from PIL import Image

    Image.fromarray(np.ascontiguousarray(image)).save(str(path), format="PNG")


def uv_sphere(center, radii, rows: int, cols: int) -> tuple[np.ndarray, np.ndarray]:
    """An ellipsoid: ``vertices ((rows - 1) * cols + 2, 3) float32`` and counter-clockwise
    (seen from outside) ``triangles (2 * rows * cols - 2 * cols, 3) uint32``.  Test and benchmark
    geometry."""
    rows, cols = int(rows), int(cols)
    theta = np.linspace(0.0, np.pi, rows + 1)[1:-1]  # polar angle from +Y, poles apart
    phi = np.linspace(0.0, 2.0 * np.pi, cols, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring = np.stack([np.sin(t) * np.sin(p), np.cos(t), np.sin(t) * np.cos(p)], axis=-1).reshape(-1, 3)
    unit = np.vstack([[0.0, 1.0, 0.0], ring, [0.0, -1.0, 0.0]])
    vertices = (unit * np.asarray(radii, dtype=np.float64) + np.asarray(center, dtype=np.float64))
    r = np.arange(rows - 2)[:, None]
    c = np.arange(cols)[None, :]
    a = 1 + r * cols + c
    b = 1 + r * cols + (c + 1) % cols
    a2, b2 = a + cols, b + cols
    quads = np.stack([np.stack([a, a2, b2], -1), np.stack([a, b2, b], -1)], axis=2).reshape(-1, 3)
    c0 = np.arange(cols)
    top = np.stack([np.zeros(cols, dtype=np.int64), 1 + c0, 1 + (c0 + 1) % cols], -1)
    last = 1 + (rows - 2) * cols
    bottom_index = len(unit) - 1
    bottom = np.stack([np.full(cols, bottom_index), last + (c0 + 1) % cols, last + c0], -1)
    triangles = np.vstack([top, quads, bottom]).astype(np.uint32)
    return vertices.astype(np.float32), triangles
