"""Shared fixtures.

``gl`` is the one place a GL context is made (an EGL surfaceless offscreen view, made once per
session); it checks ``glGetError`` before and after every test that uses it.  Other engineers:
append your fixtures at the end of this file.
"""

from __future__ import annotations

import os
import shutil
import tempfile

import numpy as np
import pytest

GL_SIZE = (320, 240)

# the levels of detail the renderers make (olga/render/detail.py) are cached in a folder of
# this run, shared by its subprocesses, not in the user's cache; removed at the end
_CACHE = tempfile.mkdtemp(prefix="olga-test-cache-")
os.environ["OLGA_CACHE_DIR"] = _CACHE
os.environ.pop("OLGA_DETAIL", None)


def pytest_sessionfinish(session, exitstatus):
    shutil.rmtree(_CACHE, ignore_errors=True)


@pytest.fixture(scope="session")
def _gl_view():
    from olga.errors import OlgaError

    try:
        from olga.render.offscreen import OffscreenView

        view = OffscreenView(*GL_SIZE, samples=4)
    except (OlgaError, OSError, ImportError) as exc:
        pytest.skip(f"no offscreen OpenGL context (EGL surfaceless): {exc}")
    yield view
    view.release()


@pytest.fixture
def gl(_gl_view):
    """The offscreen view (320 x 240, 4x MSAA where offered), current, with no GL error
    pending before the test and none left after it."""
    from OpenGL import GL

    _gl_view.make_current()
    _gl_view.resize(*GL_SIZE, samples=4)
    before = GL.glGetError()
    assert before == GL.GL_NO_ERROR, f"GL error 0x{before:04x} pending before the test"
    yield _gl_view
    _gl_view.make_current()
    after = GL.glGetError()
    assert after == GL.GL_NO_ERROR, f"the test left GL error 0x{after:04x}"


def _toy_character():
    """A small cartoon head: skin, nose, two eyes, two-sided lips (open surfaces), a
    two-sided card behind the head facing +Z, and landmarks.  Millimetres, +Y up, faces +Z."""
    from olga.character import Character, Part
    from olga.render.scene import uv_sphere

    pieces = [
        ("skin", (0, 0, 0), (80, 100, 90), (0.80, 0.52, 0.38, 1.0), False, 32, 48),
        ("nose", (0, -5, 88), (12, 16, 14), (0.85, 0.30, 0.25, 1.0), False, 12, 20),
        ("eye_left", (32, 22, 72), (14, 14, 14), (0.92, 0.92, 0.90, 1.0), False, 12, 20),
        ("eye_right", (-32, 22, 72), (14, 14, 14), (0.92, 0.92, 0.90, 1.0), False, 12, 20),
        ("lips", (0, -48, 74), (30, 9, 12), (0.62, 0.12, 0.12, 1.0), True, 12, 24),
    ]
    vertices, triangles, parts, offset, first = [], [], [], 0, 0
    for name, centre, radii, color, two_sided, rows, cols in pieces:
        v, t = uv_sphere(centre, radii, rows, cols)
        if name == "lips":  # the front half only: an open surface, needs two sides
            t = t[np.all(v[t][:, :, 2] > centre[2] - 1.0, axis=1)]
        vertices.append(v)
        triangles.append(t + offset)
        parts.append(Part(name, first, len(t), color, two_sided))
        offset += len(v)
        first += len(t)
    v = np.vstack(vertices).astype(np.float32)
    t = np.vstack(triangles).astype(np.uint32)

    def nearest(p):
        return int(np.argmin(np.linalg.norm(v - np.asarray(p, dtype=np.float32), axis=1)))

    landmarks = {"nose_tip": nearest((0, -5, 102)), "eye_left": nearest((32, 22, 86)),
                 "eye_right": nearest((-32, 22, 86))}
    return Character("toy", v, t, parts, [], landmarks)


@pytest.fixture(scope="session")
def toy_character():
    return _toy_character()


@pytest.fixture(scope="session")
def card_character():
    """Two squares side by side facing +Z at z = 0: ``front_only`` (one-sided, x < 0) and
    ``both_sides`` (two-sided, x > 0), 100 mm wide."""
    from olga.character import Character, Part

    square = np.array([[0, 0, 0], [100, 0, 0], [100, 100, 0], [0, 100, 0]], dtype=np.float32)
    v = np.vstack([square - (105, 50, 0), square + (5, -50, 0)])
    t = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]], dtype=np.uint32)
    parts = [Part("front_only", 0, 2, (0.2, 0.3, 0.8, 1.0), False),
             Part("both_sides", 2, 2, (0.8, 0.3, 0.2, 1.0), True)]
    return Character("card", v, t, parts, [], {})
