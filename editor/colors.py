"""How the editor shows influence weights: a perceptual colour map (viridis).

Weight 0 (outside the influence) is not coloured: the shaded mesh shows through.  Weights above
0 go from dark blue-violet through teal and green to yellow at 1 (viridis: lightness grows
steadily, readable by colour-blind users, and none of its colours is a skin or lip red, so a
weight of 1 on red lips does not look like the lips).  The selection is shown as a light tint
(towards white), which no weight colour is.

Pure numpy; overlay colours are linear RGB with alpha, ``(n, 4) float32`` (what
``Renderer.set_overlay_colors`` takes); the legend uses the same map in sRGB.
"""

from __future__ import annotations

import numpy as np

#: viridis (matplotlib's table), sRGB, sampled at weights 0, 0.1, ..., 1
VIRIDIS = np.array([
    [0.267004, 0.004874, 0.329415], [0.282623, 0.140926, 0.457517],
    [0.253935, 0.265254, 0.529983], [0.206756, 0.371758, 0.553117],
    [0.163625, 0.471133, 0.558148], [0.127568, 0.566949, 0.550556],
    [0.134692, 0.658636, 0.517649], [0.266941, 0.748751, 0.440573],
    [0.477504, 0.821444, 0.318195], [0.741388, 0.873449, 0.149561],
    [0.993248, 0.906157, 0.143936],
], dtype=np.float32)
STOPS = np.linspace(0.0, 1.0, len(VIRIDIS), dtype=np.float32)

#: how opaque weight colours are over the shaded mesh
ALPHA = 0.85
#: the selection: mixed towards this (linear RGB) by SELECTION_MIX
SELECTION_TINT = (1.0, 1.0, 1.0)
SELECTION_MIX = 0.6


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    c = np.asarray(c, dtype=np.float32)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4).astype(np.float32)


def weight_srgb(weights: np.ndarray) -> np.ndarray:
    """Weights ``(n,)`` in [0, 1] as sRGB colours ``(n, 3) float32`` of the map."""
    w = np.clip(np.asarray(weights, dtype=np.float32).reshape(-1), 0.0, 1.0)
    return np.stack([np.interp(w, STOPS, VIRIDIS[:, k]) for k in range(3)], axis=1).astype(np.float32)


def weight_colors(weights: np.ndarray, selection: np.ndarray | None = None) -> np.ndarray:
    """Overlay colours ``(n, 4) float32`` (linear RGB, alpha): weights by the map, weight 0
    transparent; selected vertices (``(n,) bool``) tinted light."""
    w = np.clip(np.asarray(weights, dtype=np.float32).reshape(-1), 0.0, 1.0)
    rgba = np.zeros((w.size, 4), dtype=np.float32)
    rgba[:, :3] = srgb_to_linear(weight_srgb(w))
    # the faintest weights fade in (a wide influence of tiny weights does not veil the face)
    rgba[:, 3] = np.where(w > 0.0, ALPHA * np.clip(0.35 + 6.5 * w, 0.0, 1.0), 0.0)
    if selection is not None and selection.any():
        sel = np.asarray(selection, dtype=bool)
        base = np.where((w[sel] > 0.0)[:, None], rgba[sel, :3], 0.5)
        rgba[sel, :3] = (1.0 - SELECTION_MIX) * base + SELECTION_MIX * np.asarray(SELECTION_TINT, np.float32)
        rgba[sel, 3] = 0.9
    return rgba


def legend_hex(steps: int = 64) -> list[str]:
    """The map as ``steps`` Tk colours ``#rrggbb`` from weight 0 to 1 (for the legend)."""
    rgb = np.round(255.0 * weight_srgb(np.linspace(0.0, 1.0, steps))).astype(int)
    return [f"#{r:02x}{g:02x}{b:02x}" for r, g, b in rgb]
