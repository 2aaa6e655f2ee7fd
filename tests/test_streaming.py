"""Long texts sentence by sentence (olga.speech.streaming, olga.export.stream, olga say): the
tracks at the joins, the files written as they go, the progress bar, interruptions, memory.
Real eSpeak NG throughout."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import wave
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from writehelp import wait_until_writing

from olga import cli, wav
from olga.speech import export, rules, streaming
from olga.speech.models import get_model

TEXT = ("Bob bought a lamp. Maybe a bumpy umbrella for his mum? Please bring me the map of "
        "Bombay! Five fluffy violets survived the fever. A papa, a baba, a mama.")


def olga_cmd(*args) -> list[str]:
    return [sys.executable, "-m", "olga.cli", *args]


@pytest.fixture(scope="module")
def parts():
    count, stream = streaming.stream(TEXT)
    out = list(stream)
    assert count == len(out) == 5
    return out


def test_parts_join_on_the_sample_and_track_grids_of_the_whole(parts):
    first = 0
    for p in parts:
        assert p.first_sample == first
        assert p.utterance.offset == pytest.approx(first / p.sample_rate, abs=1e-12)
        first += p.samples
        segs = p.utterance.segments
        assert segs[0].start == 0.0 or p.index == 0  # a pause over the leading silence
        assert segs[-1].end == pytest.approx(p.utterance.duration, abs=1e-12)
    ks = np.concatenate([np.arange(p.k0, p.k1) for p in parts])
    whole = rules.grid(first / parts[0].sample_rate, 200.0)
    assert np.array_equal(ks / 200.0, whole)  # every track sample of the whole, once


@pytest.mark.parametrize("model", ["rules", "cohen-massaro"])
def test_the_tracks_at_the_joins_are_those_of_the_sentences_said_as_one_utterance(parts, model):
    """Each part's tracks come from a window with a second of its neighbours on the whole
    text's grid: joined, they equal the model run on the joined utterance (the same audio).
    Each sentence alone would return to rest at every join (the old way)."""
    ts = streaming.TrackStream(model)
    ours = list(ts.parts(p.utterance for p in parts))
    utterance, tracks = streaming.collect(ours)
    ref = get_model(model).tracks(utterance)
    joins = [p.k0 for p in ours[1:]]
    # each part alone, on its own grid from its own start, over as many samples as it owns in
    # the whole (its own grid may hold one more: floor(d) + 1 >= floor(s + d) - ceil(s) + 1)
    alone = np.concatenate([get_model(model).values(p.utterance)[1][:p.k1 - p.k0]
                            for p in ours])
    for name in rules.PARAMETERS:
        a, b = tracks[name], ref[name]
        assert np.array_equal(a.times, b.times)
        diff = np.abs(a.values - b.values)
        # the landmark finder's float32 energies may, rarely, put an edge one 1 ms frame apart
        assert np.mean(diff < 1e-6) > 0.99, (name, diff.max())
        for k in joins:
            near = slice(k - 40, k + 40)  # 0.2 s either side of the join
            assert np.max(diff[near]) < 1e-6, (name, k)
    # each sentence alone (the old way: rest at both edges, its own waveform alignment)
    # differs from the whole by several degrees or percent
    worst = max(np.abs(alone[:, j] - ref[name].values).max()
                for j, name in enumerate(rules.PARAMETERS))
    assert worst > 5.0


@settings(max_examples=60, deadline=None)
@given(pads=st.lists(st.integers(0, 230), min_size=3, max_size=3))
def test_the_parts_grids_are_the_whole_grid_for_any_sample_counts(parts, pads):
    """Whatever the sentences' lengths in samples (eSpeak's vary by a few cycles with what it
    said before), the parts own every sample of the whole text's grid once, hold their own
    values, and each part's own grid from its start is at least as long as its share."""
    us = [streaming.joinable(p.utterance, False, pad) for p, pad in zip(parts[2:], pads,
                                                                        strict=True)]
    ours = list(streaming.TrackStream("rules").parts(us))
    total = sum(int(u.samples.shape[0]) for u in us)
    whole = rules.grid(total / us[0].sample_rate, 200.0)
    ks = np.concatenate([np.arange(p.k0, p.k1) for p in ours])
    assert np.array_equal(ks, np.arange(whole.shape[0]))
    for p in ours:
        assert p.own_values().shape == (p.k1 - p.k0, len(rules.PARAMETERS))
        assert rules.grid(p.utterance.duration, 200.0).shape[0] >= p.k1 - p.k0
    _utterance, tracks = streaming.collect(ours)
    assert np.array_equal(tracks[rules.PARAMETERS[0]].times, whole)


def test_parts_overlap_their_neighbours_by_one_equal_sample(parts):
    for a, b in zip(parts, parts[1:], strict=False):
        ta, tb = a.tracks(), b.tracks()
        for name in ta:
            # the last sample of a is b's first own sample; b's first is a's last own one
            assert ta[name].values[-1] == pytest.approx(b.own_values()[0][
                rules.PARAMETERS.index(name)], abs=1e-9)
            assert tb[name].values[0] == pytest.approx(a.own_values()[-1][
                rules.PARAMETERS.index(name)], abs=1e-9)
            assert ta[name].times[-1] + a.start == pytest.approx(b.k0 / 200.0, abs=1e-9)


def test_the_streamed_json_and_wav_are_the_files_of_the_whole(parts, tmp_path):
    js = export.JsonStream(tmp_path / "a.json")
    ws = wav.WavStream(tmp_path / "a.wav", parts[0].sample_rate)
    for i, p in enumerate(parts):
        js.add(p)
        ws.add(p.utterance.samples)
        if i == 1:  # nothing under the names until the end
            assert not (tmp_path / "a.json").exists() and not (tmp_path / "a.wav").exists()
    js.close()
    ws.close()
    utterance, tracks = streaming.collect(parts)
    export.write_json(utterance, tracks, tmp_path / "b.json")
    export.write_wav(utterance, tmp_path / "b.wav")
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()
    assert (tmp_path / "a.wav").read_bytes() == (tmp_path / "b.wav").read_bytes()
    doc = json.loads((tmp_path / "a.json").read_text())
    assert doc["sample_rate"] == 22050 and set(doc["tracks"]) == set(rules.PARAMETERS)
    with wave.open(str(tmp_path / "a.wav")) as w:
        assert w.getnframes() == sum(p.samples for p in parts)
        assert (w.getnchannels(), w.getsampwidth(), w.getframerate()) == (1, 2, 22050)
    assert sorted(os.listdir(tmp_path)) == ["a.json", "a.wav", "b.json", "b.wav"]


def test_an_aborted_stream_leaves_nothing(parts, tmp_path):
    (tmp_path / "a.json").write_text("old")
    js = export.JsonStream(tmp_path / "a.json")
    ws = wav.WavStream(tmp_path / "a.wav", 22050)
    js.add(parts[0])
    ws.add(parts[0].utterance.samples)
    js.abort()
    ws.abort()
    assert os.listdir(tmp_path) == ["a.json"] and (tmp_path / "a.json").read_text() == "old"


def test_olga_say_streams_and_its_json_ends_on_the_wavs_last_sample(tmp_path):
    a, j = tmp_path / "a.wav", tmp_path / "a.json"
    assert cli.main(["say", TEXT, "-o", str(a), "-o", str(j), "--quiet"]) == 0
    with wave.open(str(a)) as w:
        n, rate = w.getnframes(), w.getframerate()
    doc = json.loads(j.read_text())
    phonemes = doc["phonemes"]
    for x, y in zip(phonemes, phonemes[1:], strict=False):
        assert x["end"] == y["start"]  # the segments tile the audio, across the joins too
    assert round(phonemes[-1]["end"] * rate) == n
    times = doc["tracks"]["jaw_rotation"]["times"]
    assert times[-1] <= n / rate < times[-1] + 1 / 200.0
    # the sentences keep their pauses: about as long as the text said whole
    whole = streaming.tts.synthesize(TEXT).duration
    assert abs(n / rate - whole) < 0.1 * whole


def test_olga_say_writes_what_cannot_stream_from_the_same_parts(tmp_path):
    j, g = tmp_path / "a.json", tmp_path / "a.arkit.json"
    assert cli.main(["say", "A papa. A mama.", "-o", str(j), "-o", str(g), "--quiet"]) == 0
    doc = json.loads(j.read_text())
    arkit = json.loads(g.read_text())
    assert doc["phonemes"] and arkit


def _run_on_pty(args, env=None) -> tuple[int, str, str]:
    """Run ``args`` with stderr on a pseudo terminal; ``(status, stdout, stderr)``."""
    import pty

    master, slave = pty.openpty()
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=slave, env=env)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    out = proc.stdout.read().decode()
    return proc.wait(), out, b"".join(chunks).decode(errors="replace")


def test_the_progress_bar_shows_on_a_terminal_only(tmp_path):
    text = " ".join(["The map of Bombay is big."] * 6)
    status, _out, err = _run_on_pty(olga_cmd("say", text, "-o", str(tmp_path / "a.wav")))
    assert status == 0
    assert "6/6 sentences" in err and "ETA" in err and "s of speech" in err
    status, _out, err = _run_on_pty(olga_cmd("say", text, "-o", str(tmp_path / "a.wav"), "-q"))
    assert status == 0 and "sentences" not in err
    done = subprocess.run(olga_cmd("say", text, "-o", str(tmp_path / "b.wav")),
                          capture_output=True, text=True)
    assert done.returncode == 0 and done.stderr == ""


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT, signal.SIGKILL])
def test_a_run_killed_mid_way_leaves_no_half_written_output(tmp_path, sig):
    text = " ".join(f"Sentence number {i} says a papa and a mama." for i in range(400))
    (tmp_path / "a.json").write_text('{"old": true}')
    proc = subprocess.Popen(olga_cmd("say", text, "-o", str(tmp_path / "a.json"), "-o",
                                     str(tmp_path / "a.wav"), "-q"),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    wait_until_writing(proc, tmp_path, "a.wav", "olga say")
    proc.send_signal(sig)
    status = proc.wait(timeout=30)
    assert status != 0
    left = sorted(os.listdir(tmp_path))
    assert json.loads((tmp_path / "a.json").read_text()) == {"old": True}
    assert "a.wav" not in left
    if sig != signal.SIGKILL:  # a kill -9 cannot clean up: the dot-files stay, never the names
        assert left == ["a.json"], left


MEMORY_SCRIPT = r"""
import json, resource, sys, tempfile
from olga.speech import streaming
from olga.export import stream
from olga import export
base = "Bob bought a lamp, maybe a bumpy umbrella for his mum. Please bring me the map. "
streaming.stream(base)  # imports and a first synthesis in the baseline
list(streaming.stream(base)[1])
def hwm():
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024.0
before = hwm()
text = base * int(sys.argv[1])
folder = tempfile.mkdtemp()
request = export.Speech(text, None, {})
plan = [(f"{folder}/a.json", export.for_path("a.json")), (f"{folder}/a.wav", export.for_path("a.wav"))]
result = stream.say(request, plan, progress=False)
print(json.dumps({"before": before, "peak": hwm(), "duration": result["duration"]}))
"""


@pytest.mark.slow
def test_memory_is_bounded_by_a_sentence_not_the_text():
    """Five times the text: the peak memory grows far less than five times (the whole-text
    path holds the audio, the tracks and the JSON document of all of it)."""
    runs = {}
    for n in (8, 40):
        done = subprocess.run([sys.executable, "-c", MEMORY_SCRIPT, str(n)], capture_output=True,
                              text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        runs[n] = json.loads(done.stdout)
    grow = {n: r["peak"] - r["before"] for n, r in runs.items()}
    assert runs[40]["duration"] > 4.5 * runs[8]["duration"]
    assert grow[40] < 2.0 * grow[8] + 8.0, (runs, grow)


def _ending_just_after_a_track_sample(utterances, fps: float) -> list:
    """``utterances`` with silence added to the last so that the sound ends 4 ms after a
    sample of the tracks' 200 Hz grid at which, one fade (0.1 s) later, a frame of ``fps``
    starts: the motion then ends on that frame and the sound + the fade just after it.  Which
    side of a frame the end falls on changes from run to run otherwise: eSpeak's output for
    one text differs by a few hundred samples with what the process synthesised before."""
    from dataclasses import replace

    from olga.anim.mixer import TRACK_FADE

    *first, last = utterances
    rate = last.sample_rate
    have = sum(len(u.samples) for u in utterances) / rate
    frame = 1.0 / fps
    m = int(np.ceil((have + TRACK_FADE) / frame))  # the first frame at or after the sound + fade
    end = m * frame - TRACK_FADE + 0.004
    pad = int(round(end * rate)) - sum(len(u.samples) for u in utterances)
    assert pad >= 0
    silence = np.zeros(pad, last.samples.dtype)
    return [*first, replace(last, samples=np.concatenate([last.samples, silence]))]


@pytest.mark.gl
@pytest.mark.parametrize("ending", ["as synthesised", "just after a track sample"])
def test_a_streamed_mp4_has_the_frames_and_sound_of_the_whole_export(parts, tmp_path, gl,
                                                                     ending):
    """The streamed MP4 (two GL threads drawing the frames in turn, as the whole export) has
    the frames and the sound of the whole-text export, and the frames the timing contract
    asks for: until the sound has ended and the motion faded out after the tracks' last
    sample (frame_count(max(sound end, last track sample + fade)))."""
    import av

    from olga import video
    from olga.anim.mixer import TRACK_FADE
    from olga.video.streamed import Mp4Stream

    utterances = [p.utterance for p in parts[:2]]
    if ending != "as synthesised":
        utterances = _ending_just_after_a_track_sample(utterances, 25)
    few = list(streaming.TrackStream().parts(utterances))
    sink = Mp4Stream(tmp_path / "s.mp4", fps=25, width=96, height=72)
    for p in few:
        sink.add(p)
    assert not (tmp_path / "s.mp4").exists()
    sink.close()
    utterance, tracks = streaming.collect(few)
    whole = video.export_mp4(path=tmp_path / "w.mp4", utterance=utterance, tracks=tracks,
                             fps=25, width=96, height=72)
    assert whole.extra["contexts"] == 2

    def decoded(path):
        with av.open(str(path)) as f:
            frames = np.array([x.to_ndarray(format="rgb24") for x in f.decode(f.streams.video[0])])
        with av.open(str(path)) as f:
            sound = np.concatenate([x.to_ndarray().reshape(-1) for x in f.decode(f.streams.audio[0])])
        return frames, sound

    fs, ss = decoded(tmp_path / "s.mp4")
    fw, sw = decoded(tmp_path / "w.mp4")
    motion_end = max(track.end for track in tracks.values()) + TRACK_FADE
    due = video.frame_count(max(utterance.duration, motion_end), 25)
    assert fs.shape == fw.shape and fs.shape[0] == whole.frames == sink.frames == due
    if ending != "as synthesised":  # the case where "sound end + fade" is one frame too many
        assert max(track.end for track in tracks.values()) < utterance.duration
        assert video.frame_count(utterance.duration + TRACK_FADE, 25) == due + 1
    # the same pixels (in a process that rendered other characters first, llvmpipe may round
    # a few edge pixels differently between any two exports: tests/test_video.py sees it too)
    same = np.mean(fs == fw)
    assert same > 0.999 and np.abs(fs.astype(int) - fw.astype(int)).mean() < 0.05, same
    assert np.array_equal(ss, sw)
    assert sorted(os.listdir(tmp_path)) == ["s.mp4", "w.mp4"]


@pytest.mark.gl
@pytest.mark.parametrize("failing", ["olga-draw-0", "olga-draw-1"])
def test_a_drawing_error_in_a_streamed_mp4_reaches_the_caller_and_leaves_nothing(
        parts, tmp_path, gl, monkeypatch, failing):
    """The streamed MP4 draws with two GL threads in turn: a drawing that fails on either one
    is raised in the caller (by add or close), the sink's abort (the stream's driver calls it)
    leaves no file, every thread of the export stops."""
    from drawfault import GL_THREADS, export_threads_left, fail_third_draw_on

    from olga.video.streamed import Mp4Stream

    seen = fail_third_draw_on(monkeypatch, failing)
    few = list(streaming.TrackStream().parts(p.utterance for p in parts[:2]))
    sink = Mp4Stream(tmp_path / "s.mp4", fps=25, width=64, height=48)
    with pytest.raises(ValueError, match=f"drawing fell over on {failing}"):
        try:
            for p in few:
                sink.add(p)
            sink.close()
        except BaseException:
            sink.abort()
            raise
    assert set(GL_THREADS) <= set(seen)  # both threads drew
    assert list(tmp_path.iterdir()) == []
    assert not export_threads_left()


def test_the_streamed_path_takes_texts_longer_than_the_whole_path_limit():
    from olga.speech import ssml

    long = "A papa. " * (ssml.MAX_TEXT // 8 + 10)
    count, stream = streaming.stream(long)
    assert count > 6000
    first = next(stream)
    assert first.index == 0 and first.samples > 0
    stream.close()
    with pytest.raises(ssml.SpeechInputError, match="at most"):
        streaming.stream("a" * (streaming.MAX_STREAM_TEXT + 1))


def test_nothing_to_say_is_a_clear_error(tmp_path):
    assert cli.main(["say", "   ", "-o", str(tmp_path / "a.json")]) == 2
    assert list(Path(tmp_path).iterdir()) == []


def test_live_speech_starts_with_the_first_sentence_and_joins_the_next_without_seams():
    """``olga::say`` with a player (a real-time clock): the first sentence plays while the
    later ones are not synthesised yet; each next one is fetched before the sound runs out and
    its tracks continue the previous ones as the whole would have them."""
    import warnings

    from olga.anim.clock import RealClock
    from olga.session import Session
    from olga.speech.speaker import Request, Speaker, TextSource

    text = "Bob bought a lamp. Maybe a bumpy umbrella for his mum? A papa, a baba, a mama."
    session = Session(clock=RealClock())
    speaker = Speaker.of(session)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # no audio device here: the player runs silent
        speaker.say(Request(TextSource(text)))
        spoken = speaker.last
        assert spoken is not None and speaker.player is not None
        # the first sentence (and the second, its context) synthesised; it alone is playing
        assert len(spoken.parts) == 1
        assert speaker.player.duration == pytest.approx(spoken.parts[0][1].duration)
        deadline = time.monotonic() + 30
        while speaker.busy and time.monotonic() < deadline:
            session.tick()
            time.sleep(0.01)
    assert not speaker.busy and len(spoken.parts) == 3
    utterance, tracks = spoken.utterance(), spoken.tracks()
    ref = get_model("rules").tracks(utterance)
    joins = np.cumsum([p[1].samples.shape[0] for p in spoken.parts])[:-1] / 22050.0
    for name in rules.PARAMETERS:
        a, b = tracks[name], ref[name]
        assert np.array_equal(np.round(a.times, 9), np.round(b.times, 9))
        for t in joins:
            near = np.abs(a.times - t) < 0.2
            assert np.max(np.abs(a.values[near] - b.values[near])) < 1e-6, (name, t)


def test_olga_say_without_outputs_plays_sentence_by_sentence():
    done = subprocess.run(olga_cmd("say", "A papa. A mama."), capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 2 and "p" in lines[0] and "m" in lines[1]  # one line per sentence


def test_piper_streams_by_sentence_the_same_way():
    pytest.importorskip("piper")
    count, stream = streaming.stream("Bob bought a lamp. Maybe a bumpy umbrella for his mum? "
                                     "Please bring me the map of Bombay.", voice="piper")
    parts = list(stream)
    assert count == len(parts) == 3
    assert all(p.utterance.info["backend"] == "piper" for p in parts)
    utterance, tracks = streaming.collect(parts)
    ref = get_model("rules").tracks(utterance)
    for name in rules.PARAMETERS:
        assert np.max(np.abs(tracks[name].values - ref[name].values)) < 1e-6, name


def test_the_first_sentence_is_written_before_anything_passes_over_the_whole_text(
        tmp_path, monkeypatch):
    """With the progress bar on (a terminal) the sentences are counted once the first one is
    in the files, not before: the first audio of a long text does not wait for its length."""
    import io

    from olga import export as exporters
    from olga.export import stream

    seen: list[str] = []

    class Order:
        def stream(self, request, path):
            return self

        def add(self, part):
            seen.append(f"part {part.index}")

        def close(self):
            return None

        def abort(self):
            pass

    counted = streaming.sentence_count

    def count(*args, **kw):
        seen.append("count")
        return counted(*args, **kw)

    monkeypatch.setattr(streaming, "sentence_count", count)
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    wav_path = tmp_path / "a.wav"
    plan = [(wav_path, exporters.for_path(wav_path)), ("order", Order())]
    result = stream.say(exporters.Speech(TEXT, None, {}), plan, progress=True)
    assert seen == ["part 0", "count", "part 1", "part 2", "part 3", "part 4"]
    assert result["sentences"] == 5 and "5/5 sentences" in sys.stderr.getvalue()
    assert wave.open(str(wav_path)).getnframes() == result["samples"]


def test_olga_say_plays_the_sentences_it_writes_to_a_file(capsys):
    """``olga say TEXT`` (no outputs) plays the sentences of ``olga say TEXT -o x.wav``: the
    same pieces, phonemes and pauses between them (eSpeak NG's length varies by a few ms from
    one synthesis to the next, so not sample for sample), each started or queued as soon as it
    is synthesised."""
    import warnings

    from olga import export as exporters
    from olga.speech import say_cli
    from olga.speech.audio import Player

    class Heard(Player):  # the real player (silent here: no sound card), what it was given
        def __init__(self):
            super().__init__(open_stream=self._no_device)
            self.given: list = []

        @staticmethod
        def _no_device(sample_rate, callback):
            raise RuntimeError("no sound card in the test")

        def start(self, utterance):
            self.given.append(utterance)
            super().start(utterance)

        def enqueue(self, utterance):
            self.given.append(utterance)
            super().enqueue(utterance)

    text = "A papa. A baba, a mama."
    _n, stream = streaming.stream(text)
    written = [p.utterance for p in stream]
    player = Heard()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert say_cli._play_streamed(exporters.Speech(text, None, {}), player=player) == 0
    assert len(player.given) == len(written) == 2
    for heard, file in zip(player.given, written, strict=True):
        assert [s.phoneme for s in heard.segments] == [s.phoneme for s in file.segments]
        assert abs(heard.duration - file.duration) < 0.02
    assert player.duration == pytest.approx(sum(u.duration for u in written), abs=0.03)
    printed = capsys.readouterr().out.splitlines()
    assert printed == [" ".join(s.phoneme for s in u.segments if not s.is_pause)
                       for u in written]
