"""The orbit camera: matrices, presets, picking rays.  GL-free."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from olga.errors import OlgaError
from olga.render.camera import Camera, look_at, perspective

W, H = 400, 300


def test_front_view_looks_down_minus_z():
    cam = Camera(target=(0, 0, 0), distance=500)
    assert np.allclose(cam.eye, (0, 0, 500))
    v = cam.view_matrix()
    assert v.shape == (4, 4) and v.dtype == np.float32
    assert np.allclose(v @ [0, 0, 0, 1], (0, 0, -500, 1))
    assert np.allclose(v @ [1, 0, 0, 0], (1, 0, 0, 0))  # +X (the character's left) is screen right


def test_projection_maps_near_and_far_to_the_depth_range():
    p = perspective(40.0, 1.5, 10.0, 1000.0)
    near = p @ [0, 0, -10, 1]
    far = p @ [0, 0, -1000, 1]
    assert np.isclose(near[2] / near[3], -1.0) and np.isclose(far[2] / far[3], 1.0)


def test_yaw_moves_the_eye_towards_the_characters_left():
    cam = Camera(distance=100)
    cam.orbit(90, 0)
    assert np.allclose(cam.eye, (100, 0, 0), atol=1e-9)


def test_pitch_is_clamped_and_yaw_wraps():
    cam = Camera()
    cam.orbit(0, 200)
    assert cam.pitch == 89.0
    cam.orbit(370, -400)
    assert cam.pitch == -89.0 and np.isclose(cam.yaw, 10.0)


def test_zoom_divides_distance_within_limits():
    cam = Camera(distance=1000, min_distance=100, max_distance=2000)
    cam.zoom(2.0)
    assert cam.distance == 500
    cam.zoom(100.0)
    assert cam.distance == 100
    cam.zoom(0.001)
    assert cam.distance == 2000
    with pytest.raises(OlgaError, match="positive"):
        cam.zoom(0)


def test_pan_pixels_keeps_the_point_under_the_mouse():
    cam = Camera(target=(0, 0, 0), distance=800)
    before = cam.project([(0, 0, 0)], W, H)[0]
    cam.pan_pixels(30, -20, H)  # drag right and up
    after = cam.project([(0, 0, 0)], W, H)[0]
    assert np.allclose(after - before, (30, -20), atol=1e-6)


@settings(max_examples=60, deadline=None)
@given(
    yaw=st.floats(-180, 180), pitch=st.floats(-80, 80), x=st.floats(0, W), y=st.floats(0, H),
    depth=st.floats(0.05, 0.95),
)
def test_unproject_inverts_project(yaw, pitch, x, y, depth):
    cam = Camera(target=(10, 20, 30), distance=600, yaw=yaw, pitch=pitch)
    point = cam.unproject(x, y, depth, W, H)
    assert np.allclose(cam.project([point], W, H)[0], (x, y), atol=1e-3)


@settings(max_examples=60, deadline=None)
@given(yaw=st.floats(-180, 180), pitch=st.floats(-80, 80),
       p=st.tuples(*(st.floats(-100, 100),) * 3))
def test_ray_through_a_projected_point_passes_through_it(yaw, pitch, p):
    cam = Camera(distance=700, yaw=yaw, pitch=pitch)
    x, y = cam.project([p], W, H)[0]
    origin, direction = cam.ray(x, y, W, H)
    assert np.isclose(np.linalg.norm(direction), 1.0)
    offset = np.asarray(p) - origin
    distance_to_ray = np.linalg.norm(offset - (offset @ direction) * direction)
    assert distance_to_ray < 1e-3 * np.linalg.norm(offset)


def test_look_at_straight_down_is_finite():
    v = look_at((0, 100, 0), (0, 0, 0))
    assert np.all(np.isfinite(v))


def test_presets_frame_the_character(toy_character):
    v = toy_character.rest_vertices
    body = Camera.preset("body", toy_character, aspect=W / H)
    p = body.project(v, W, H)
    assert p[:, 0].min() > 0 and p[:, 0].max() < W and p[:, 1].min() > 0 and p[:, 1].max() < H
    face = Camera.preset("face", toy_character, aspect=W / H)
    eyes = v[[toy_character.landmarks["eye_left"], toy_character.landmarks["eye_right"]]]
    e = face.project(eyes, W, H)
    assert 0 < e[:, 0].min() < W / 2 < e[:, 0].max() < W  # both eyes in view, either side
    assert np.all((e[:, 1] > 0) & (e[:, 1] < H / 2 + 10))  # above (or at) the middle
    with pytest.raises(OlgaError, match="unknown camera preset 'side'"):
        Camera.preset("side", toy_character)


def test_face_preset_of_a_tall_character_frames_the_head():
    from types import SimpleNamespace

    v = np.random.default_rng(1).uniform((-200, 0, -100), (200, 1700, 100), (2000, 3)).astype(np.float32)
    face = Camera.preset("face", SimpleNamespace(rest_vertices=v, landmarks={}))
    assert face.target[1] > 1400 and face.distance < 1500
