"""The orbit camera: GL-free, numpy only.

Conventions: millimetres, +Y up, the character looks towards +Z; angles in degrees.  The camera
orbits a *target* point: ``yaw`` turns it about +Y (0 = in front of the character, on its +Z side,
positive = towards the character's left, +X), ``pitch`` raises it (positive = looking down from
above).  Matrices are ``(4, 4) float32``, column vectors (``clip = P @ V @ [x, y, z, 1]``), so
they are uploaded to GL with ``transpose=True``.  Pixel coordinates are Tk's: ``(0, 0)`` is the
top-left corner of the view, ``x`` to the right, ``y`` down.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from olga.errors import OlgaError

#: landmark names tried, in order, for the eye centres of the "face" preset
EYE_LANDMARKS = (
    ("eye_left_center", "eye_right_center"),
    ("eye_center_left", "eye_center_right"),
    ("eye_l", "eye_r"),
    ("left_eye", "right_eye"),
    ("eye_left", "eye_right"),
)

PRESETS = ("face", "body")

# navigation: the one set the main window, its fallback view and the editor all use
#: degrees of orbit per pixel dragged
ORBIT_PER_PIXEL = 0.4
#: zoom factor per wheel step (closer; its inverse moves away)
ZOOM_STEP = 1.12


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """View matrix ``(4, 4) float32`` of an eye at ``eye (3,)`` looking at ``target (3,)``."""
    eye = np.asarray(eye, dtype=np.float64)
    f = np.asarray(target, dtype=np.float64) - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, up)
    if np.linalg.norm(s) < 1e-9:  # looking straight up or down: any side vector will do
        s = np.cross(f, (0.0, 0.0, -1.0))
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.identity(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m.astype(np.float32)


def perspective(fov_y: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL projection matrix ``(4, 4) float32``; ``fov_y`` in degrees, vertical."""
    f = 1.0 / math.tan(math.radians(fov_y) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m.astype(np.float32)


def fit_distance(radius: float, fov_y: float, aspect: float = 1.0, margin: float = 1.1) -> float:
    """Distance at which a sphere of ``radius`` fills the view (the narrower of the two fovs)."""
    half = math.radians(fov_y) / 2.0
    half_x = math.atan(math.tan(half) * min(aspect, 1.0))
    return margin * radius / math.sin(min(half, half_x))


@dataclass
class Camera:
    """An orbit camera.  Mutable: ``orbit``, ``zoom`` and ``pan`` change it in place.

    ``near`` and ``far`` of ``None`` follow the distance (``distance / 100`` and
    ``distance * 50``), so zooming never clips the character.
    """

    target: np.ndarray = field(default_factory=lambda: np.zeros(3))
    distance: float = 1000.0
    yaw: float = 0.0
    pitch: float = 0.0
    fov: float = 30.0
    near: float | None = None
    far: float | None = None
    min_distance: float = 1.0
    max_distance: float = 1.0e6

    def __post_init__(self):
        self.target = np.asarray(self.target, dtype=np.float64).reshape(3).copy()

    # ------------------------------------------------------------ construction

    @classmethod
    def preset(cls, name: str, character, vertices=None, aspect: float = 4.0 / 3.0) -> Camera:
        """The camera named ``name`` ("face" or "body") framing ``character``.

        ``vertices (n, 3)`` default to the character's rest vertices.  "face" frames the head
        (eye-centre and ``nose_tip`` landmarks if present, else the top of the bounds), "body"
        the whole character, both from the front, a little from above.
        """
        if name not in PRESETS:
            raise OlgaError(f"unknown camera preset {name!r}: expected one of {', '.join(PRESETS)}")
        v = np.asarray(character.rest_vertices if vertices is None else vertices, dtype=np.float64)
        lo, hi = v.min(axis=0), v.max(axis=0)
        cam = cls(fov=30.0, pitch=5.0)
        if name == "body":
            cam.target = (lo + hi) / 2.0
            radius = float(np.linalg.norm(hi - lo)) / 2.0
            cam.distance = fit_distance(radius, cam.fov, aspect, margin=1.0)
            cam.pitch = 3.0
        else:
            centre, radius, depth = _face_frame(character, v, lo, hi)
            cam.target = centre
            cam.distance = fit_distance(radius, cam.fov, aspect, margin=1.05) + depth
        cam.min_distance = max(1.0, cam.distance / 50.0)
        cam.max_distance = cam.distance * 50.0
        return cam

    def copy(self) -> Camera:
        return Camera(
            self.target.copy(), self.distance, self.yaw, self.pitch, self.fov,
            self.near, self.far, self.min_distance, self.max_distance,
        )

    # --------------------------------------------------------------- geometry

    @property
    def eye(self) -> np.ndarray:
        """The camera position ``(3,) float64``."""
        yaw, pitch = math.radians(self.yaw), math.radians(self.pitch)
        direction = np.array(
            [math.cos(pitch) * math.sin(yaw), math.sin(pitch), math.cos(pitch) * math.cos(yaw)]
        )
        return self.target + self.distance * direction

    def clip_planes(self) -> tuple[float, float]:
        near = self.near if self.near is not None else self.distance / 100.0
        far = self.far if self.far is not None else self.distance * 50.0
        return near, far

    def view_matrix(self) -> np.ndarray:
        """World (character space) to eye space, ``(4, 4) float32``."""
        return look_at(self.eye, self.target)

    def projection_matrix(self, aspect: float) -> np.ndarray:
        """Eye space to clip space for a view ``aspect = width / height``, ``(4, 4) float32``."""
        near, far = self.clip_planes()
        return perspective(self.fov, aspect, near, far)

    def project(self, points, width: int, height: int) -> np.ndarray:
        """Pixel coordinates ``(k, 2) float64`` (Tk convention) of world ``points (k, 3)``."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        m = self.projection_matrix(width / height).astype(np.float64) @ self.view_matrix()
        clip = np.c_[p, np.ones(len(p))] @ m.T
        ndc = clip[:, :2] / clip[:, 3:4]
        return np.c_[(ndc[:, 0] + 1.0) * 0.5 * width, (1.0 - ndc[:, 1]) * 0.5 * height]

    def unproject(self, x: float, y: float, depth: float, width: int, height: int) -> np.ndarray:
        """The world point ``(3,) float64`` at pixel ``(x, y)`` and window ``depth`` in [0, 1]."""
        m = self.projection_matrix(width / height).astype(np.float64) @ self.view_matrix()
        ndc = np.array([2.0 * x / width - 1.0, 1.0 - 2.0 * y / height, 2.0 * depth - 1.0, 1.0])
        p = np.linalg.solve(m, ndc)
        return p[:3] / p[3]

    def ray(self, x: float, y: float, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
        """The picking ray through pixel ``(x, y)``: ``origin (3,)`` (the eye) and unit
        ``direction (3,)``, both float64 in character space."""
        origin = self.eye
        far_point = self.unproject(x, y, 1.0, width, height)
        d = far_point - origin
        return origin, d / np.linalg.norm(d)

    # ------------------------------------------------------------ interaction

    def orbit(self, dx: float, dy: float) -> None:
        """Turn by ``dx`` degrees of yaw and ``dy`` degrees of pitch (pitch kept within ±89)."""
        self.yaw = (self.yaw + dx + 180.0) % 360.0 - 180.0
        self.pitch = max(-89.0, min(89.0, self.pitch + dy))

    def zoom(self, factor: float) -> None:
        """Move closer by ``factor`` (> 1 closer, < 1 farther); distance kept within limits."""
        if not factor > 0:
            raise OlgaError(f"camera zoom factor must be positive, got {factor!r}")
        self.distance = max(self.min_distance, min(self.max_distance, self.distance / factor))

    def pan(self, dx: float, dy: float) -> None:
        """Move the target by ``dx`` to the right and ``dy`` up of the view, in units of the
        view height at the target (so ``pan(0, 1)`` moves the view one screen up)."""
        v = self.view_matrix().astype(np.float64)
        right, up = v[0, :3], v[1, :3]
        screen = 2.0 * self.distance * math.tan(math.radians(self.fov) / 2.0)
        self.target = self.target + screen * (dx * right + dy * up)

    def pan_pixels(self, dx: float, dy: float, height: int) -> None:
        """Pan so that the point under the mouse follows a drag of ``(dx, dy)`` pixels."""
        self.pan(-dx / max(height, 1), dy / max(height, 1))

    def as_dict(self) -> dict:
        return {
            "target": [float(t) for t in self.target], "distance": float(self.distance),
            "yaw": float(self.yaw), "pitch": float(self.pitch), "fov": float(self.fov),
        }


def _face_frame(character, v: np.ndarray, lo: np.ndarray, hi: np.ndarray):
    """Centre ``(3,)``, radius and the depth of the centre behind the face (mm) of the face of
    a character with vertices ``v (n, 3)``."""
    landmarks = getattr(character, "landmarks", {}) or {}
    eyes = next(((a, b) for a, b in EYE_LANDMARKS if a in landmarks and b in landmarks), None)
    height = float(hi[1] - lo[1])
    if eyes is not None:
        left, right = v[landmarks[eyes[0]]], v[landmarks[eyes[1]]]
        eye_mid = (left + right) / 2.0
        eye_span = float(np.linalg.norm(left - right))
        if "nose_tip" in landmarks:
            nose = v[landmarks["nose_tip"]]
            centre = eye_mid + 0.6 * (nose - eye_mid)
        else:
            centre = eye_mid - np.array([0.0, 0.3 * eye_span, 0.0])
        # orbit about the middle of the head, not its front: the eyes are about 1.2 eye
        # spans in front of it (a human head is about three eye spans deep)
        centre[2] = max(eye_mid[2] - 1.2 * eye_span, lo[2])
        return centre, 1.6 * eye_span, eye_mid[2] - centre[2]
    # no eye landmarks: the head is the whole mesh if it is head-sized, else its top eighth
    if height < 400.0:
        return (lo + hi) / 2.0, float(np.linalg.norm(hi - lo)) / 2.0 * 0.8, 0.0
    head = v[v[:, 1] > hi[1] - height / 8.0]
    hlo, hhi = head.min(axis=0), head.max(axis=0)
    return (hlo + hhi) / 2.0, float(np.linalg.norm(hhi - hlo)) / 2.0, 0.0
