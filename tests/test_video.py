"""olga.video: the exported MP4 decoded with PyAV.

One video of "a papa, a mama, a baba." (25 fps, 320 x 240, the small test head, whose geometry
the pixel thresholds below were measured on) is made per module.  Checked: streams and codecs, frame count and timestamps (frame k at k / fps), audio
length and alignment with the speech samples, the mouth region changing with the speech, and
synchrony (frames inside the acoustic closure of /p/ and /m/ show closed lips, an open vowel
shows open lips), the frame-exactness of the picture (frame k equals a fresh render of the
session at k / fps), atomic output and the errors.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from olga.speech.speaker import say_utterance

av = pytest.importorskip("av")

pytestmark = [pytest.mark.slow, pytest.mark.gl]

TEXT = "a papa, a mama, a baba."
FPS = 25.0
SIZE = (320, 240)


def _character():
    from olga import paths

    path = paths.CHARACTERS / "testhead.glb"
    if not path.exists():
        pytest.skip(f"{path} is missing (python characters/build_testhead.py)")
    return path


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    from olga import video
    from olga.errors import OlgaError

    path = tmp_path_factory.mktemp("video") / "papa.mp4"
    try:
        info = video.export_mp4(TEXT, path, fps=FPS, width=SIZE[0], height=SIZE[1],
                                character=_character(), progress=False)
    except (OlgaError, OSError, ImportError) as exc:
        pytest.skip(f"cannot export video here: {exc}")
    return info


@pytest.fixture(scope="module")
def decoded(exported):
    """``frames (n, h, w, 3) uint8``, frame times (s), ``audio (k,) float32``, stream facts."""
    with av.open(str(exported.path)) as c:
        vs, aus = c.streams.video[0], c.streams.audio[0]
        facts = {
            "video_codec": vs.codec_context.name, "audio_codec": aus.codec_context.name,
            "pix_fmt": vs.codec_context.pix_fmt, "width": vs.codec_context.width,
            "height": vs.codec_context.height, "sample_rate": aus.codec_context.sample_rate,
            "audio_samples": aus.duration,  # stream duration in 1/sample_rate units
            "audio_time_base": aus.time_base, "container_s": c.duration / 1e6,
        }
        frames, times = [], []
        for f in c.decode(video=0):
            frames.append(f.to_ndarray(format="rgb24"))
            times.append(float(f.pts * f.time_base))
    with av.open(str(exported.path)) as c:
        chunks, first_pts = [], None
        for f in c.decode(audio=0):
            if first_pts is None:
                first_pts = f.pts
            chunks.append(f.to_ndarray().reshape(-1))
    facts["audio_first_pts"] = first_pts
    return np.stack(frames), np.array(times), np.concatenate(chunks), facts


def test_streams_are_h264_yuv420p_and_aac(decoded):
    _, _, _, facts = decoded
    assert facts["video_codec"] == "h264"
    assert facts["pix_fmt"] == "yuv420p"
    assert (facts["width"], facts["height"]) == SIZE
    assert facts["audio_codec"] == "aac"
    assert facts["sample_rate"] == 22050


def test_frame_count_and_timestamps(exported, decoded):
    """frames = ceil(D * fps), D = max(end of audio, end of motion); frame k at k / fps."""
    from olga.anim.mixer import TRACK_FADE
    from olga.video import frame_count

    frames, times, _, facts = decoded
    utt = exported.extra["utterance"]
    motion = max(tr.end for tr in exported.extra["tracks"].values()) + TRACK_FADE
    expected = frame_count(max(utt.duration, motion), FPS)
    assert expected == math.ceil(max(utt.duration, motion) * FPS - 1e-9)
    assert len(frames) == exported.frames == expected
    np.testing.assert_allclose(times, np.arange(len(frames)) / FPS, atol=1e-6)
    assert exported.duration == pytest.approx(len(frames) / FPS)
    assert facts["container_s"] == pytest.approx(len(frames) / FPS, abs=1.0 / FPS)


def test_audio_duration_matches_video(exported, decoded):
    frames, _, audio, facts = decoded
    video_s = len(frames) / FPS
    sr = facts["sample_rate"]
    stream_s = float(facts["audio_samples"] * facts["audio_time_base"])
    assert abs(stream_s - video_s) <= 1.0 / FPS  # within one frame
    # the decoder hands out whole AAC frames: at most 1024 samples past the end
    assert video_s - 1.0 / FPS <= len(audio) / sr <= video_s + 1024 / sr
    assert exported.sound_end == pytest.approx(exported.extra["utterance"].duration)


def test_audio_starts_with_the_first_frame(exported, decoded):
    """The decoded audio is the speech, not shifted: cross-correlation peaks at lag 0 (±1 ms)."""
    _, _, audio, facts = decoded
    assert facts["audio_first_pts"] in (0, None) or facts["audio_first_pts"] <= 0
    speech = exported.extra["utterance"].float_samples()
    n = len(speech)
    a = audio[:n + 2048].astype(np.float64)
    s = speech.astype(np.float64)
    size = 1 << int(np.ceil(np.log2(len(a) + len(s))))
    xc = np.fft.irfft(np.fft.rfft(a, size) * np.conj(np.fft.rfft(s, size)), size)
    lags = np.r_[np.arange(0, size // 2), np.arange(-size // 2, 0)]
    best = lags[np.argmax(xc)]
    assert abs(best) <= 0.001 * facts["sample_rate"], f"audio shifted by {best} samples"
    # and it is the same sound (AAC at 96 kbit/s keeps the waveform close)
    corr = np.corrcoef(a[:n], s)[0, 1]
    assert corr > 0.9


# ---------------------------------------------------------------------------- the mouth


def _session_at(exported, t):
    """A fresh session saying the same utterance, at time ``t``: vertices and character."""
    from olga import video

    session = video.manual_session(_character(), FPS)
    say_utterance(session, exported.extra["utterance"], exported.extra["tracks"])
    session.clock.set(t)
    return session.tick(t), session.character


def _mouth_column(exported, frame, t):
    """The pixels ``(m, 3)`` of the centre column under the upper lip at frame time ``t``
    (projected ``upper_lip_center`` landmark, 12 px down), and that landmark's pixel."""
    vertices, character = _session_at(exported, t)
    cam = exported.extra["camera"]
    lm = character.landmark_positions(vertices)
    (x, y), = cam.project([lm["upper_lip_center"]], *SIZE)
    x, y = int(round(x)), int(round(y))
    return frame[y + 1:y + 8, x - 1:x + 2].astype(np.int32).mean(axis=1), (x, y)


def _gap_pixels(column) -> int:
    """Dark pixels (the mouth cavity: mean RGB < 95; lips and skin are > 105) in the 7 px
    under the upper lip's centre (the lower lip, when closed, is about 10 px high here)."""
    return int((column.mean(axis=1) < 95).sum())


def _mouth_box(exported):
    from olga import charfile

    character = charfile.load(_character())
    lm = character.landmark_positions(character.rest_vertices)
    pts = exported.extra["camera"].project(
        [lm[k] for k in ("upper_lip_center", "mouth_corner_left", "mouth_corner_right")], *SIZE)
    x0, x1 = int(pts[:, 0].min()) - 4, int(pts[:, 0].max()) + 4
    y0 = int(pts[0, 1]) - 8
    return slice(y0, y0 + 30), slice(x0, x1)


def _closures(exported, audio, sr, names):
    from olga.speech.align import acoustic_closures

    segs = exported.extra["utterance"].segments
    n = len(exported.extra["utterance"].samples)
    samples = np.clip(audio[:n] * 32768.0, -32768, 32767).astype(np.int16)
    return [(segs[i].phoneme, a, b) for i, a, b in acoustic_closures(samples, sr, segs, names)]


def _frames_inside(a, b):
    return [k for k in range(int(math.ceil(a * FPS)), int(math.floor(b * FPS)) + 1)]


def test_mouth_region_changes_with_speech(exported, decoded):
    """Mouth area differs strongly between an /m/ closure frame and an open-vowel frame; the
    forehead does not move at all."""
    frames, _, audio, facts = decoded
    ms = _closures(exported, audio, facts["sample_rate"], ("m",))
    assert ms, "no acoustic closure of /m/ found in the decoded audio"
    phon, a, b = ms[0]
    k_m = _frames_inside(a, b)[0] if _frames_inside(a, b) else int(round((a + b) / 2 * FPS))
    jaw = exported.extra["tracks"]["jaw_rotation"]
    k_open = int(round(jaw.times[np.argmax(jaw.values)] * FPS))
    rows, cols = _mouth_box(exported)
    mouth_diff = np.abs(frames[k_m][rows, cols].astype(int) - frames[k_open][rows, cols]).mean()
    forehead = (slice(20, 50), cols)
    still_diff = np.abs(frames[k_m][forehead].astype(int) - frames[k_open][forehead]).mean()
    assert mouth_diff > 15.0, f"mouth area barely changes ({mouth_diff:.1f})"
    assert still_diff < 2.0
    # and over the whole video the mouth moves a lot more than the rest of the face
    motion = np.abs(np.diff(frames[:, rows, cols].astype(np.int16), axis=0)).mean(axis=(1, 2, 3))
    assert motion.max() > 5.0


def test_closure_frames_show_closed_lips(exported, decoded):
    """Synchrony: every frame inside the acoustic closure of /p/, /b/ and /m/ (found in the decoded
    audio) shows the lips closed (no cavity under the upper lip); the open vowel shows it."""
    frames, _, audio, facts = decoded
    closures = _closures(exported, audio, facts["sample_rate"], ("p", "b", "m"))
    assert {p for p, _, _ in closures} == {"p", "b", "m"}
    checked = 0
    for phon, a, b in closures:
        for k in _frames_inside(a, b):
            column, where = _mouth_column(exported, frames[k], k / FPS)
            gap = _gap_pixels(column)
            assert gap == 0, (f"/{phon}/ closure {a:.3f}-{b:.3f} s: frame {k} "
                              f"(t = {k / FPS:.3f} s) shows {gap} px of open mouth at {where}")
            checked += 1
    assert checked >= 3
    jaw = exported.extra["tracks"]["jaw_rotation"]
    k_open = int(round(jaw.times[np.argmax(jaw.values)] * FPS))
    column, _ = _mouth_column(exported, frames[k_open], k_open / FPS)
    assert _gap_pixels(column) >= 4


def test_frame_k_is_the_state_at_k_over_fps(exported, decoded, gl):
    """A fresh render of the session at t = k / fps matches frame k (up to H.264 error) better
    than renders half a frame earlier or later, at the frame where the mouth moves fastest.
    The renders go through the same RGB -> yuv420p -> RGB conversion as the video."""
    from olga.render.renderer import Renderer

    frames, _, _, _ = decoded
    jaw = exported.extra["tracks"]["jaw_rotation"]
    speed = np.abs(np.gradient(jaw.values, jaw.times))
    k = int(round(jaw.times[np.argmax(speed)] * FPS))  # where the mouth moves fastest
    rows, cols = _mouth_box(exported)
    errors = {}
    renderer = None
    half = 0.5 / FPS
    for dt in (0.0, -half, half):
        vertices, character = _session_at(exported, k / FPS + dt)
        if renderer is None:
            renderer = Renderer(character)
        renderer.update(vertices, character.normals(vertices))
        image = gl.render(renderer, exported.extra["camera"])
        image = (av.VideoFrame.from_ndarray(np.ascontiguousarray(image), format="rgb24")
                 .reformat(format="yuv420p").to_ndarray(format="rgb24"))
        errors[dt] = np.abs(image[rows, cols].astype(int) - frames[k][rows, cols]).mean()
    renderer.release()
    assert errors[0.0] < 5.0, errors  # H.264 error at CRF 18: 2.4-2.8 on still frames here
    assert errors[0.0] < 0.75 * min(errors[-half], errors[half]), errors


# ---------------------------------------------------------------------------- the file


def test_output_is_atomic_and_errors_are_clear(tmp_path, exported):
    from olga import video
    from olga.errors import OlgaError

    target = tmp_path / "keep.mp4"
    target.write_bytes(b"old")
    with pytest.raises(OlgaError, match="even"):
        video.export_mp4("a", target, width=321, height=240)
    with pytest.raises(OlgaError, match=r"\.mp4"):
        video.export_mp4("a", tmp_path / "x.avi")
    with pytest.raises(OlgaError, match="does not exist"):
        video.export_mp4("a", tmp_path / "no" / "x.mp4")
    with pytest.raises(OlgaError, match="fps"):
        video.export_mp4("a", target, fps=0)
    with pytest.raises(OlgaError, match="empty"):
        video.export_mp4("  ", target)

    def boom(session):
        session.at(0.05, lambda: 1 / 0)

    with pytest.raises(ZeroDivisionError):
        video.export_mp4("a ma", target, width=64, height=48, setup=boom)
    assert target.read_bytes() == b"old"  # untouched by the failed exports
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.mp4"]  # no temp file left


def test_soundtrack_mix_places_clips():
    from olga.video import Soundtrack

    st = Soundtrack()
    st.add(np.full(10, 16384, np.int16), 100, start=0.5)
    st.add(np.full(5, 0.25, np.float32), 100, start=0.52)
    assert st.end == pytest.approx(0.6)
    x = st.mix(1.0)
    assert x.shape == (100,)
    assert x[:50].max() == 0 and x[50] == pytest.approx(0.5) and x[53] == pytest.approx(0.75)
    assert x[60:].max() == 0
    with pytest.raises(Exception, match="Hz"):
        st.add(np.zeros(3, np.int16), 200)


def test_render_script_films_a_tcl_script(tmp_path):
    from olga import video

    script = tmp_path / "nod.tcl"
    script.write_text("olga::traj jaw_rotation {0.2 15 0.4 0}\n"
                      "olga::at 0.5 {olga::traj mouth_width {0.1 60 0.2 0}}\n")
    out = tmp_path / "nod.mp4"
    info = video.render_script(script, out, fps=20, width=96, height=72)
    assert not isinstance(info, int)
    # the callback at 0.5 s starts motion that ends at 0.7 s: filmed until then
    assert info.frames == video.frame_count(0.7, 20) or info.frames == video.frame_count(0.7, 20) + 1
    with av.open(str(out)) as c:
        assert c.streams.video[0].frames == info.frames
        assert not c.streams.audio
    bad = tmp_path / "bad.tcl"
    bad.write_text("exit 4\n")
    assert video.render_script(bad, tmp_path / "bad.mp4", width=96, height=72) == 4
    assert not (tmp_path / "bad.mp4").exists()


def test_default_character_speaks_in_the_video(tmp_path):
    """With the default character (Olga once she exists): lips closed (landmark gap) at the
    acoustic closure of /m/, and the mouth area of the picture changes from /m/ to the vowel."""
    from olga import paths, video
    from olga.speech.align import acoustic_closures

    out = tmp_path / "olga.mp4"
    info = video.export_mp4("a mama", out, fps=FPS, width=SIZE[0], height=SIZE[1],
                            character=paths.default_character(), progress=False)
    utt, cam = info.extra["utterance"], info.extra["camera"]
    with av.open(str(out)) as c:
        frames = [f.to_ndarray(format="rgb24") for f in c.decode(video=0)]
    closures = acoustic_closures(utt.samples, utt.sample_rate, utt.segments, ("m",))
    assert closures
    session = video.manual_session(paths.default_character(), FPS)
    say_utterance(session, utt, info.extra["tracks"])
    _, a, b = closures[0]
    k_m = int(round((a + b) / 2 * FPS))
    jaw = info.extra["tracks"]["jaw_rotation"]
    k_open = int(round(jaw.times[np.argmax(jaw.values)] * FPS))
    session.clock.set(k_m / FPS)
    lm = session.character.landmark_positions(session.tick(k_m / FPS))
    gap = np.linalg.norm(np.subtract(lm["upper_lip_center"], lm["lower_lip_center"]))
    assert gap < 1.5, f"lips {gap:.2f} mm apart in the /m/ closure frame"
    px = cam.project([lm["upper_lip_center"], lm["mouth_corner_left"], lm["mouth_corner_right"]],
                     *SIZE)
    x0, x1 = int(px[:, 0].min()) - 3, int(px[:, 0].max()) + 3
    y0 = int(px[0, 1]) - 6
    box = (slice(y0, y0 + 20), slice(x0, x1))
    diff = np.abs(frames[k_m][box].astype(int) - frames[k_open][box]).mean()
    assert diff > 8.0, f"mouth area changes by only {diff:.1f} between /m/ and the vowel"


def test_render_script_hears_olga_say(tmp_path):
    """olga::say in a filmed script puts its sound on the session's soundtrack: the MP4 has the
    speech, starting when the script said it (here 0.3 s in, through olga::at)."""
    from olga import video

    script = tmp_path / "say.tcl"
    script.write_text("olga::at 0.3 {olga::say {a mama}}\n")
    out = tmp_path / "say.mp4"
    info = video.render_script(script, out, character=_character(), fps=FPS, width=96,
                               height=72)
    assert not isinstance(info, int)
    from olga import speech

    said = speech.synthesize("a mama").duration  # eSpeak varies by ~10 ms between calls
    assert info.sample_rate == 22050 and info.sound_end == pytest.approx(0.3 + said, abs=0.03)
    with av.open(str(out)) as c:
        assert c.streams.audio[0].codec_context.name == "aac"
        audio = np.concatenate([f.to_ndarray().reshape(-1) for f in c.decode(audio=0)])
    sr = 22050
    onset = np.flatnonzero(np.abs(audio) > 0.02)[0] / sr
    assert 0.3 <= onset < 0.45
    assert abs(audio[: int(0.29 * sr)]).max() < 1e-3
    assert info.frames == video.frame_count(info.duration, FPS)


def test_camera_moves_of_a_script_are_filmed(tmp_path):
    """A camera orbit in a callback (no parameter moving then) still changes the picture."""
    from olga import video

    script = tmp_path / "orbit.tcl"
    script.write_text("olga::camera preset face\nolga::at 0.2 {olga::camera orbit 30 0}\n")
    out = tmp_path / "orbit.mp4"
    info = video.render_script(script, out, character=_character(), fps=FPS, width=96,
                               height=72, duration=0.4)
    assert info.frames == 10
    with av.open(str(out)) as c:
        frames = [f.to_ndarray(format="rgb24").astype(int) for f in c.decode(video=0)]
    assert np.abs(frames[1] - frames[0]).mean() < 1.0
    assert np.abs(frames[8] - frames[0]).mean() > 3.0


def test_pipelined_export_writes_the_same_frames_as_the_serial_path(tmp_path, exported, decoded,
                                                                   monkeypatch):
    """The exporter reads back through pixel-pack buffers and encodes on a thread; the old
    serial path (``pipeline=False``) is kept: both hand the encoder the same frames, exactly,
    and give the same decoded frames and audio."""
    from olga import video
    from olga.video import encode

    given: dict[str, list[np.ndarray]] = {"serial": [], "pipelined": [], "one_context": []}
    into = given["serial"]
    real = encode.Mp4Writer.encode_frame

    def keep(self, frame):  # the yuv420p frames as the encoder gets them
        into.append(frame.to_ndarray().copy())
        real(self, frame)

    monkeypatch.setattr(encode.Mp4Writer, "encode_frame", keep)
    info = exported.extra
    serial = video.export_mp4(utterance=info["utterance"], tracks=info["tracks"],
                              path=tmp_path / "serial.mp4", fps=FPS, width=SIZE[0],
                              height=SIZE[1], character=_character(), progress=False,
                              pipeline=False)
    into = given["pipelined"]
    video.export_mp4(utterance=info["utterance"], tracks=info["tracks"],
                     path=tmp_path / "pipelined.mp4", fps=FPS, width=SIZE[0], height=SIZE[1],
                     character=_character(), progress=False, pipeline=True)
    into = given["one_context"]
    one = video.export_mp4(utterance=info["utterance"], tracks=info["tracks"],
                           path=tmp_path / "one.mp4", fps=FPS, width=SIZE[0], height=SIZE[1],
                           character=_character(), progress=False, pipeline=True, contexts=1)
    assert exported.extra["pipeline"] is True and serial.extra["pipeline"] is False
    # by default two GL threads, each with its own context and renderer, take frames in turn
    assert exported.extra["contexts"] == 2 and one.extra["contexts"] == 1
    assert serial.frames == exported.frames == len(given["serial"]) == len(given["pipelined"])
    # bit-identical at the encoder's input, in frame order (the frames differ from one to the
    # next: a frame out of place would show): the evaluation plan's vertex order depends on the
    # rig alone (not on time), and every read-back path gives the same pixels
    serial_frames = given["serial"]
    assert sum(not np.array_equal(a, b)
               for a, b in zip(serial_frames, serial_frames[1:], strict=False)) > 10
    for name in ("pipelined", "one_context"):
        assert all(np.array_equal(a, b) for a, b in zip(given["serial"], given[name],
                                                        strict=True)), name
    frames, _, audio, _ = decoded
    with av.open(str(serial.path)) as c:
        old = np.stack([f.to_ndarray(format="rgb24") for f in c.decode(video=0)])
    assert old.shape == frames.shape
    # After the encoder the decoded frames agree but, now and then, for a few edge pixels:
    # in a process that has drawn other things before, two encodes of the same yuv420p frames
    # occasionally decode a little differently (seen only after tests/test_render.py's
    # comparisons, with x264 threaded or not; an open question of the encoding, not of Olga's
    # frames, which the check above holds exactly).
    diff = np.abs(old.astype(int) - frames.astype(int))
    moved = (diff.max(axis=3) > 0).mean(axis=(1, 2))
    assert moved.max() < 0.01 and diff.mean() < 0.05, (float(moved.max()), float(diff.mean()))
    stages = exported.extra["stages_ms"]
    assert {"tick", "draw", "readback", "copy", "thread_convert", "thread_encode", "gl_cpu",
            "thread_cpu"} <= set(stages)
    # the GL threads' own CPU: some, and no more than the wall time of their jobs
    assert 0 < stages["gl_cpu"] <= stages["upload"] + stages["turn_wait"] + stages["draw"] + 1.0
    assert "encode" in serial.extra["stages_ms"]


def test_an_encoder_error_on_the_thread_reaches_the_caller(tmp_path, monkeypatch):
    from olga import video

    calls = []

    def broken(self, frame):
        calls.append(frame.pts)
        if len(calls) == 3:
            raise RuntimeError("encoder fell over")
        frame.pts = self.frames
        self.frames += 1
        for packet in self.video.encode(frame):
            self.container.mux(packet)

    monkeypatch.setattr(video.Mp4Writer, "encode_frame", broken)
    target = tmp_path / "x.mp4"
    with pytest.raises(RuntimeError, match="encoder fell over"):
        video.export_mp4("a ma", target, width=64, height=48, character=_character(),
                         progress=False)
    assert not target.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no temp file left
    from drawfault import export_threads_left

    assert not export_threads_left()


def test_an_error_on_either_gl_thread_reaches_the_caller(tmp_path, monkeypatch):
    """The frames are dealt to two GL threads in turn: a drawing that fails on either one is
    raised in the caller (not an echo of it from the other thread), nothing is written and
    every thread of the export stops."""
    from drawfault import GL_THREADS, export_threads_left, fail_third_draw_on

    from olga import video

    for failing in GL_THREADS:
        with monkeypatch.context() as patch:
            seen = fail_third_draw_on(patch, failing)
            target = tmp_path / "x.mp4"
            with pytest.raises(ValueError, match=f"drawing fell over on {failing}"):
                video.export_mp4("a ma pa", target, width=64, height=48,
                                 character=_character(), progress=False)
        assert set(GL_THREADS) <= set(seen)  # both threads drew
        assert not target.exists() and list(tmp_path.iterdir()) == []
        assert not export_threads_left()


def test_one_gl_context_when_a_second_cannot_be_made(tmp_path, monkeypatch, caplog):
    """A second offscreen context that cannot be made leaves one GL thread (the reason in the
    log) and the same frames."""
    from olga import video
    from olga.render import offscreen
    from olga.video import encode

    real = offscreen.OffscreenView
    made = []
    frames: dict[str, list[np.ndarray]] = {"two": [], "one": []}
    into = frames["two"]
    real_encode = encode.Mp4Writer.encode_frame

    def keep(self, frame):  # the yuv420p frames as the encoder gets them (see above)
        into.append(frame.to_ndarray().copy())
        real_encode(self, frame)

    monkeypatch.setattr(encode.Mp4Writer, "encode_frame", keep)

    def view(*args, **kwargs):
        made.append(args)
        if len(made) == 2:
            raise RuntimeError("no second EGL context here")
        return real(*args, **kwargs)

    from olga import speech

    utterance = speech.synthesize("a ma pa")
    tracks = speech.tracks(utterance)
    for name in ("two", "one"):
        made.clear()
        into = frames[name]
        if name == "one":
            monkeypatch.setattr(offscreen, "OffscreenView", view)
        with caplog.at_level("WARNING", logger="olga.video.render"):
            info = video.export_mp4(utterance=utterance, tracks=tracks,
                                    path=tmp_path / f"{name}.mp4", width=64, height=48,
                                    character=_character(), progress=False)
        assert info.extra["contexts"] == (2 if name == "two" else 1)
    assert "no second GL context (RuntimeError: no second EGL context here)" in caplog.text
    assert len(frames["two"]) == len(frames["one"]) > 10
    assert all(np.array_equal(a, b) for a, b in zip(frames["two"], frames["one"], strict=True))


def test_every_mp4_goes_through_one_commit_or_abort_path(tmp_path):
    """Mp4Output: nothing at the target unless the block ends well; audio that came only after
    the frames were encoded is muxed in without re-encoding them."""
    from olga.video import Mp4Output

    target = tmp_path / "v.mp4"
    target.write_bytes(b"old")
    image = np.full((48, 64, 3), 120, np.uint8)
    with pytest.raises(RuntimeError, match="stop"):
        with Mp4Output(target, 64, 48, 25.0) as mp4:
            mp4.write(image)
            raise RuntimeError("stop")
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.mp4"]
    with Mp4Output(target, 64, 48, 25.0) as mp4:  # opened without audio
        for _ in range(25):
            mp4.write(image)
        mp4.finish(np.sin(np.arange(22050) / 10.0).astype(np.float32) * 0.5, 22050)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.mp4"]
    with av.open(str(target)) as c:
        assert c.streams.audio[0].codec_context.sample_rate == 22050
        frames = list(c.decode(video=0))
    assert len(frames) == 25 and frames[0].pts == 0


def test_audio_encoded_on_its_thread_is_the_same_and_its_errors_reach_the_caller(tmp_path):
    """Mp4Output.start_audio encodes the track on a thread while frames are still written: the
    decoded sound is the one finish(audio) writes; an error on that thread is raised by the
    block (nothing at the target, no thread left); misuse is named."""
    from drawfault import export_threads_left

    from olga.errors import OlgaError
    from olga.video import Mp4Output

    image = np.full((48, 64, 3), 90, np.uint8)
    sound = (np.sin(np.arange(22050) / 7.0) * 0.4).astype(np.float32)

    def decoded_audio(path):
        with av.open(str(path)) as c:
            return np.concatenate([f.to_ndarray().reshape(-1) for f in c.decode(audio=0)])

    with Mp4Output(tmp_path / "after.mp4", 64, 48, 25.0, 22050) as mp4:
        for _ in range(25):
            mp4.write(image)
        mp4.finish(sound)
    with Mp4Output(tmp_path / "beside.mp4", 64, 48, 25.0, 22050) as mp4:
        mp4.write(image)
        mp4.start_audio(sound)
        with pytest.raises(OlgaError, match="started already"):
            mp4.start_audio(sound)
        for _ in range(24):  # muxed while the audio thread muxes its packets
            mp4.write(image)
        mp4.finish()
    assert np.array_equal(decoded_audio(tmp_path / "after.mp4"),
                          decoded_audio(tmp_path / "beside.mp4"))
    with Mp4Output(tmp_path / "silent.mp4", 64, 48, 25.0) as mp4:
        mp4.write(image)
        with pytest.raises(OlgaError, match="without an audio stream"):
            mp4.start_audio(sound)
    target = tmp_path / "bad.mp4"
    with pytest.raises(ValueError):
        with Mp4Output(target, 64, 48, 25.0, 22050) as mp4:
            mp4.write(image)
            mp4.start_audio(np.array(["loud"]))  # no samples: fails on the thread
            mp4.finish()
    assert not target.exists() and not export_threads_left()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["after.mp4", "beside.mp4", "silent.mp4"]


def test_ctrl_c_during_a_two_context_export_leaves_nothing(tmp_path):
    """Ctrl-C (KeyboardInterrupt on the exporting thread) while both GL threads and the encoder
    have frames: it reaches the caller, every thread stops, no file is left."""
    from drawfault import export_threads_left

    from olga import speech
    from olga.speech.speaker import say_utterance
    from olga.video import manual_session, render_session

    utterance = speech.synthesize("a ma pa")
    session = manual_session(_character(), FPS)
    say_utterance(session, utterance, speech.tracks(utterance), "rules")

    def interrupt(_session, k):
        if k == 9:
            raise KeyboardInterrupt

    target = tmp_path / "x.mp4"
    with pytest.raises(KeyboardInterrupt):
        render_session(session, target, duration=2.0, fps=FPS, width=64, height=48,
                       progress=False, before_frame=interrupt)
    assert not target.exists() and list(tmp_path.iterdir()) == []
    assert not export_threads_left()
