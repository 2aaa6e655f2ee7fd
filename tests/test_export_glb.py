"""olga.export.glb: the character with its speech as a morph-target animation in one glTF file.

One take of Olga saying "a papa, five moons." (25 fps) is exported per module.  Checked: the
Khronos validator (no errors, no warnings), the round trip (frame k rebuilt from the file's
base mesh and morph target k equals ``Character.evaluate`` at t = k / fps through a session,
positions and normals), the animation (LINEAR weights, one-hot at the keyframes), the sparse
targets, the sound next to the file, trimesh reading it, and the offscreen renderer drawing a
rebuilt frame as it draws the character evaluated directly.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import wave
from pathlib import Path

import numpy as np
import pytest

from olga.speech.speaker import say_utterance

ROOT = Path(__file__).resolve().parents[1]
TEXT = "a papa, five moons."
FPS = 25.0


@pytest.fixture(scope="module")
def spoken():
    from olga import speech

    try:
        utterance = speech.synthesize(TEXT)
    except Exception as exc:  # noqa: BLE001 - no TTS here
        pytest.skip(f"no speech synthesis here: {exc}")
    return utterance, speech.tracks(utterance)


@pytest.fixture(scope="module")
def exported(spoken, tmp_path_factory):
    from olga.export import glb, take

    utterance, tracks = spoken
    tk = take.of_speech(utterance, tracks, fps=FPS, text=TEXT)
    path = tmp_path_factory.mktemp("glb") / "papa.glb"
    summary = glb.EXPORTER.write(tk, path)
    return tk, path, summary


@pytest.fixture(scope="module")
def animation(exported):
    from olga.export import glb

    return glb.read(exported[1])


def session_frames(spoken, frames):
    """``(k, t, vertices)`` of a fresh session saying the utterance, as the video takes them."""
    from olga import video

    utterance, tracks = spoken
    session = video.manual_session(None, FPS)
    session.soundtrack = video.Soundtrack()
    say_utterance(session, utterance, tracks)
    return session, video.SessionFrames(session, FPS, duration=frames / FPS)


def test_passes_the_khronos_validator(exported):
    node = shutil.which("node")
    if not node or not (ROOT / ".tools/gltf/node_modules/gltf-validator").exists():
        pytest.fail("the Khronos glTF validator is not installed: run `make setup`")
    env = dict(os.environ, NODE_PATH=str(ROOT / ".tools/gltf/node_modules"))
    run = subprocess.run([node, str(ROOT / "tools/validate_gltf.js"), str(exported[1])],
                         capture_output=True, text=True, env=env, timeout=120)
    report = json.loads(run.stdout)
    errors = [m for m in report["issues"]["messages"] if m["severity"] == 0]
    assert report["issues"]["numErrors"] == 0, errors
    assert report["issues"]["numWarnings"] == 0, report["issues"]["messages"]
    assert report["info"]["hasMorphTargets"] and report["info"]["animationCount"] == 1


def test_frame_k_is_the_character_at_k_over_fps(exported, animation, spoken):
    tk, _, _ = exported
    session, frames = session_frames(spoken, tk.frames)
    character = session.character
    worst = worst_normal = 0.0
    for k, t, vertices in frames:
        assert t == k / FPS
        assert np.array_equal(tk.vertices(k), vertices)  # the take is the session's frame
        direct = character.evaluate(session.values)
        worst = max(worst, float(np.abs(animation.pose(k) - direct).max()))
        worst_normal = max(worst_normal, float(
            np.abs(animation.normals(k) - character.normals(direct)).max()))
    assert frames.count == tk.frames == len(animation.targets)
    assert worst <= 1e-3, worst  # mm
    assert worst_normal <= 2e-4, worst_normal


def test_the_mouth_moves_and_closes_in_the_file(exported, animation):
    tk, _, _ = exported
    character = tk.character
    lm = character.landmarks
    gap = np.array([np.linalg.norm(animation.pose(k)[lm["upper_lip_center"]]
                                   - animation.pose(k)[lm["lower_lip_center"]])
                    for k in range(tk.frames)])
    assert gap.max() > 5.0 and gap.min() < 0.5, (gap.min(), gap.max())  # mm


def test_weights_are_one_hot_at_keyframes_and_interpolate_linearly(exported, animation):
    tk, path, _ = exported
    doc = animation.doc
    sampler = doc["animations"][0]["samplers"][0]
    assert sampler["interpolation"] == "LINEAR"
    node = doc["animations"][0]["channels"][0]["target"]
    mesh = doc["meshes"][doc["nodes"][node["node"]]["mesh"]]
    assert node["path"] == "weights" and "targets" in mesh["primitives"][0]
    np.testing.assert_allclose(animation.times, np.arange(tk.frames) / FPS, atol=1e-6)
    assert np.array_equal(animation.weights, np.eye(tk.frames))
    # halfway between keyframes the weights are (e_k + e_k+1) / 2: the mean of the two poses
    k = tk.frames // 2
    half = 0.5 * (animation.weights[k] + animation.weights[k + 1])
    mid = animation.rest + np.tensordot(half, animation.targets, 1)
    np.testing.assert_allclose(mid, 0.5 * (animation.pose(k) + animation.pose(k + 1)), atol=1e-4)


def test_only_the_moving_parts_carry_sparse_targets(exported, animation):
    """Each moving part (lips, lower teeth, tongue, skin ...) is a node and mesh of its own
    with the targets; the last node holds the still parts without: a viewer keeps morph data
    for the moving parts' vertices only, once."""
    tk, _, _ = exported
    doc = animation.doc
    driven = [c["target"]["node"] for c in doc["animations"][0]["channels"]]
    assert all(c["sampler"] == 0 for c in doc["animations"][0]["channels"])
    meshes = [doc["meshes"][doc["nodes"][i]["mesh"]] for i in driven]
    still = doc["meshes"][doc["nodes"][-1]["mesh"]]
    assert doc["nodes"][0]["children"] == list(range(1, len(doc["nodes"])))
    assert not any("targets" in p for p in still["primitives"])
    parts = {m["primitives"][0]["extras"]["part"] for m in meshes}
    assert {"upper_lip", "lower_lip", "skin"} <= parts
    assert len(parts) + len(still["primitives"]) == sum(1 for p in tk.character.parts if p.count)
    animated = 0
    for mesh in meshes:
        assert len(mesh["primitives"]) == 1
        n = doc["accessors"][mesh["primitives"][0]["attributes"]["POSITION"]]["count"]
        animated += n
        targets = mesh["primitives"][0]["targets"]
        assert len(targets) == tk.frames == len(mesh["weights"])
        assert len(mesh["extras"]["targetNames"]) == tk.frames
        for t in targets:
            for attr in ("POSITION", "NORMAL"):
                acc = doc["accessors"][t[attr]]
                assert "bufferView" not in acc and acc["count"] == n
                assert 1 <= acc["sparse"]["count"] <= n
    assert animated < tk.character.n_vertices / 2


def test_sound_is_written_next_to_the_file(exported, spoken):
    tk, path, summary = exported
    audio = json.loads(path.read_bytes()[20:20 + int.from_bytes(path.read_bytes()[12:16],
                                                                   "little")])["extras"]["olga"]
    assert audio["format"] == "olga-animation" and audio["fps"] == FPS
    assert audio["audio"]["uri"] == "papa.wav"
    with wave.open(str(path.with_suffix(".wav"))) as w:
        assert w.getframerate() == spoken[0].sample_rate
        seconds = w.getnframes() / w.getframerate()
    assert seconds == pytest.approx(tk.duration, abs=1e-3)  # padded to the take, as in a video
    assert seconds >= spoken[0].duration
    assert "KiB/s" in summary


def test_trimesh_reads_the_mesh(exported):
    trimesh = pytest.importorskip("trimesh")
    tk, path, _ = exported
    scene = trimesh.load(str(path))
    faces = sum(len(g.faces) for g in scene.geometry.values())
    assert faces == len(tk.character.triangles)


@pytest.mark.gl
def test_a_rebuilt_frame_renders_like_the_character(exported, animation, gl):
    from olga.render.camera import Camera
    from olga.render.renderer import Renderer

    tk, _, _ = exported
    character = tk.character
    lm = character.landmarks["lower_lip_center"]
    k = int(np.argmax(np.linalg.norm(animation.targets[:, lm], axis=1)))  # mouth most open
    renderer = Renderer(character)
    try:
        images = []
        for vertices, normals in ((animation.pose(k), animation.normals(k)),
                                  (tk.vertices(k), character.normals(tk.vertices(k)))):
            renderer.update(vertices, normals)
            cam = Camera.preset("face", character, tk.vertices(k), 320 / 240)
            images.append(gl.render(renderer, cam).astype(int))
        rest = character.rest_vertices
        renderer.update(rest, character.normals(rest))
        images.append(gl.render(renderer, cam).astype(int))
    finally:
        renderer.release()
    assert np.abs(images[0] - images[1]).max() <= 2
    assert (np.abs(images[0] - images[2]).sum(axis=2) > 30).mean() > 0.002  # the mouth is open
