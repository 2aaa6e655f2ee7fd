"""Where the ovens are: on the panel, on the window, and in Olga's space.

The window shows the 3D view (``view_w`` x ``view_h`` pixels, top left) with the oven panel to
its right.  A point of the panel is given a place in the scene by extending the 3D view's
camera past the view's edge: the ray through that window pixel meets the *screen plane*, the
plane facing the camera ``depth`` mm in front of Olga's eyes.  Looking or pointing at that
point, she looks or points at the oven as the viewer sees it; :func:`hit` goes the other way
(where a gaze or pointing ray meets the screen plane, as a window pixel), for the tests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from olga.demos.microwave.ovens import OVENS

#: the oven bodies on the panel: (x0, y0) of each, in panel pixels; size OVEN_W x OVEN_H
OVEN_W, OVEN_H = 150, 96
SLOTS = ((30, 70), (205, 70), (380, 70), (118, 300), (292, 300))


@dataclass
class Layout:
    view_w: int = 560
    view_h: int = 600
    panel_x: int = 560  # the panel's left edge, window pixels from the view's left edge
    panel_y: int = 0
    panel_w: int = 560
    panel_h: int = 600
    depth: float = 400.0  # the screen plane, mm in front of the eyes

    def box(self, key: str) -> tuple[float, float, float, float]:
        """The oven body's rectangle in window pixels (relative to the view's top left)."""
        i = [o.key for o in OVENS].index(key)
        x, y = SLOTS[i]
        return (self.panel_x + x, self.panel_y + y, self.panel_x + x + OVEN_W,
                self.panel_y + y + OVEN_H)

    def centre(self, key: str) -> tuple[float, float]:
        x0, y0, x1, y1 = self.box(key)
        return (x0 + x1) / 2, (y0 + y1) / 2

    def inside(self, key: str, px: float, py: float, margin: float = 0.0) -> bool:
        x0, y0, x1, y1 = self.box(key)
        return x0 - margin <= px <= x1 + margin and y0 - margin <= py <= y1 + margin


def camera_from(d: dict):
    """A :class:`olga.render.camera.Camera` from ``olga::camera get``'s dict."""
    from olga.render.camera import Camera

    return Camera(target=np.asarray(d["target"], dtype=float), distance=float(d["distance"]),
                  yaw=float(d["yaw"]), pitch=float(d["pitch"]), fov=float(d["fov"]))


def _plane(camera, eyes: np.ndarray, depth: float) -> tuple[np.ndarray, np.ndarray]:
    forward = np.asarray(camera.target, float) - np.asarray(camera.eye, float)
    forward /= np.linalg.norm(forward)
    point = np.asarray(eyes, float) - forward * depth  # towards the viewer
    return point, forward


def target_point(camera, layout: Layout, eyes, px: float, py: float) -> np.ndarray:
    """The scene point (mm) shown at window pixel ``(px, py)`` on the screen plane."""
    origin, direction = camera.ray(px, py, layout.view_w, layout.view_h)
    point, normal = _plane(camera, eyes, layout.depth)
    t = float(np.dot(point - origin, normal) / np.dot(direction, normal))
    return origin + t * direction


def hit(camera, layout: Layout, eyes, origin, direction) -> tuple[float, float] | None:
    """The window pixel where the ray ``origin + s direction`` (s > 0) meets the screen plane;
    None if it points away from it."""
    point, normal = _plane(camera, eyes, layout.depth)
    direction = np.asarray(direction, float)
    denom = float(np.dot(direction, normal))
    if abs(denom) < 1e-9:
        return None
    s = float(np.dot(point - np.asarray(origin, float), normal) / denom)
    if s <= 0:
        return None
    x = np.asarray(origin, float) + s * direction
    px, py = camera.project(x[None], layout.view_w, layout.view_h)[0]
    return float(px), float(py)
