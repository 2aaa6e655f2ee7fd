"""The timeline panel: the plot's time <-> pixel mapping, the last utterance, scrubbing (widget
free, on a manual clock), and the panel in the main window under Xvfb (marker ``gui``)."""

from __future__ import annotations

import os
import time

import numpy as np
import pytest
from tclhelp import headless_interp, run_frames
from windowhelp import open_main_window, pump

from olga import paths
from olga.anim.clock import ManualClock
from olga.session import Session
from olga.speech import export, speaker, timeline, tts
from olga.speech.models import get_model
from olga.speech.rules import PARAMETERS


@pytest.fixture(scope="module")
def character():
    return Session(clock=ManualClock()).load(paths.default_character())


@pytest.fixture(scope="module")
def spoken():
    u = tts.synthesize("a papa")
    return u, get_model("rules").tracks(u)


def closure_time(utterance, tracks, phoneme: str = "p") -> float:
    """When the lips are most closed during the first /p/ (or other bilabial)."""
    p = next(s for s in utterance.segments if s.phoneme == phoneme)
    ts = np.linspace(p.start, p.end, 50)
    return float(ts[np.argmax(tracks["bilabial_occlusion"].at(ts))])


_interp = headless_interp
run = run_frames


def info(interp) -> dict:
    words = interp.tk.splitlist(interp.eval("olga::timeline info"))
    return dict(zip(words[::2], words[1::2], strict=True))


# ---------------------------------------------------------------------------- the mapping


def test_layout_maps_time_to_columns_and_back():
    lay = export.PlotLayout.fit(1100, 380, 7, 1.75)
    assert lay.x(0.0) == lay.x0 == 190 and lay.x(1.75) == pytest.approx(lay.x1) == 1080
    ts = np.linspace(0, 1.75, 50)
    assert np.allclose(lay.t(lay.x(ts)), ts)
    assert lay.t(0) == 0.0 and lay.t(5000) == pytest.approx(1.75)  # clipped to the utterance
    assert lay.top < lay.y_labels < lay.row_top(0) < lay.bottom <= lay.height - lay.axis_h
    assert lay.row_top(7) == lay.bottom


@pytest.mark.parametrize("height", [220, 380, 600, 1200])
def test_layout_fits_the_height(height):
    lay = export.PlotLayout.fit(900, height, 7, 2.0)
    assert lay.bottom + lay.axis_h <= height
    assert height - (lay.bottom + lay.axis_h) < 7  # the rows use the height (rounding only)
    assert lay.lab_h >= 20


def test_natural_layout_is_the_plot_of_olga_say():
    lay = export.PlotLayout.fit(1600, None, 7, 2.0)
    assert (lay.top, lay.wave_h, lay.lab_h, lay.row_h, lay.axis_h) == (40, 150, 34, 90, 40)
    assert lay.height == 40 + 150 + 34 + 7 * 90 + 40


def test_plot_image_at_a_size_puts_curves_where_the_layout_says(spoken):
    u, tracks = spoken
    img = np.asarray(export.plot_image(u, tracks, 1000, 360).convert("RGB"))
    assert img.shape == (360, 1000, 3)
    lay = export.plot_layout(u, tracks, 1000, 360)
    r = export.plot_names(tracks).index("bilabial_occlusion")
    band = img[lay.row_top(r) + 1:lay.row_top(r + 1), lay.x0 + 1:lay.x1]
    ink = (np.abs(band.astype(int) - 255).sum(axis=2) > 120).any(axis=0)
    assert ink.mean() > 0.9  # a curve across the whole row
    col = int(lay.x(closure_time(u, tracks))) - lay.x0 - 1
    ys = np.nonzero(np.abs(band[:, col].astype(int) - (140, 86, 75)).sum(axis=1) < 60)[0]
    assert ys.size and ys.min() < 0.25 * band.shape[0]  # closed (high) in the middle of /p/


# ---------------------------------------------------------------------------- the last utterance


def test_no_utterance_yet(character):
    tcl = _interp(character)
    m = timeline.model(tcl.session)
    assert m.spoken is None and m.playhead() is None and not m.playing()
    assert m.image(800, 300) is None and m.layout(800, 300) is None
    d = info(tcl)
    assert d["id"] == "" and d["playing"] == "0" and d["shown"] == "0"
    r = tcl.evaluate("olga::timeline scrub 0.1")
    assert r.code == 1 and "nothing has been said yet" in r.result
    r = tcl.evaluate("olga::timeline show")
    assert r.code == 1 and "needs the main window" in r.result


def test_last_utterance_follows_say_and_its_queue(character):
    tcl = _interp(character)
    s = tcl.session
    heard = []
    speaker.Speaker.of(s).subscribe(lambda ev: heard.append((ev.kind, ev.id)),
                                    kinds={"start", "end"})
    first = int(tcl.eval('olga::say "a papa"'))
    second = int(tcl.eval('olga::say "mama"'))  # waits for the first
    m = timeline.model(s)
    assert m.spoken.id == first and m.playing()
    sp = m.spoken
    assert sp.start == pytest.approx(0.0) and sp.duration > 0.5
    assert set(sp.tracks()) >= set(PARAMETERS)
    run(tcl, 0.3)
    assert m.playhead() == pytest.approx(0.3, abs=0.011)  # the playhead follows the clock
    assert float(info(tcl)["playhead"]) == pytest.approx(0.3, abs=0.011)
    run(tcl, sp.duration - 0.3 + 0.05)
    assert m.spoken.id == second and m.spoken.start == pytest.approx(sp.duration, abs=0.011)
    assert not sp.active
    run(tcl, 2.0)
    assert not m.playing() and m.playhead() is None and info(tcl)["text"] == "mama"
    assert heard == [("start", first), ("end", first), ("start", second), ("end", second)]


def test_parts_join_on_one_time_base(character):
    tcl = _interp(character)
    tcl.eval('olga::say "Hello there. A papa."')
    sp = timeline.model(tcl.session).spoken
    assert len(sp.parts) == 2  # sentence by sentence
    (o0, u0, _), (o1, u1, _) = sp.parts
    assert o0 == 0.0 and o1 == pytest.approx(u0.duration)
    u = sp.utterance()
    assert u.duration == pytest.approx(u0.duration + u1.duration)
    for name, tr in sp.tracks().items():
        assert np.all(np.diff(tr.times) > 0)
        t = o1 + 0.5 * u1.duration
        assert tr.at(t) == pytest.approx(sp.parts[1][2][name].at(t - o1), abs=1e-6)


def test_join_tracks_drops_overlap():
    from olga.anim.track import Track

    joined = speaker.join_tracks([
        (0.0, {"a": Track([0.0, 0.5, 1.0], [0, 10, 20])}),
        (1.0, {"a": Track([0.0, 0.5], [30, 40])}),
    ])
    assert joined["a"].times.tolist() == [0.0, 0.5, 1.0, 1.5]
    assert joined["a"].values.tolist() == [0, 10, 20, 40]
    # the join's grid point computed from another offset (a streamed sentence's): the same
    # time to rounding, kept once (a near-duplicate once made the joined grid one point longer
    # than the whole utterance's, now and then)
    joined = speaker.join_tracks([
        (0.0, {"a": Track([0.0, 0.5, 1.0], [0, 10, 20])}),
        (1.0 + 2e-12, {"a": Track([0.0, 0.5], [30, 40])}),
    ])
    assert len(joined["a"].times) == 4 and joined["a"].values.tolist() == [0, 10, 20, 40]


# ---------------------------------------------------------------------------- scrubbing


def test_scrub_shows_the_articulation_without_sound(character):
    tcl = _interp(character)
    s = tcl.session
    tcl.eval('olga::say "a papa"')
    m = timeline.model(s)
    r = tcl.evaluate("olga::timeline scrub 0.1")
    assert r.code == 1 and "while the utterance plays" in r.result
    run(tcl, m.spoken.duration + 0.5)
    t = closure_time(m.spoken.utterance(), m.spoken.tracks())
    values = m.scrub_values(t)
    assert set(values) == set(PARAMETERS) & set(s.mixer.parameters)
    assert values["bilabial_occlusion"] >= 95
    words = tcl.tk.splitlist(tcl.eval(f"olga::timeline scrub {t}"))
    assert float(dict(zip(words[::2], words[1::2], strict=True))["bilabial_occlusion"]) >= 95
    run(tcl, 0.05)
    assert s.values["bilabial_occlusion"] >= 95  # the face shows it ...
    assert s.mixer.base["bilabial_occlusion"] == 0  # ... without changing the held values
    assert not s.busy()  # and nothing moves: the window's loop may sleep
    assert m.playhead() == pytest.approx(t) and float(info(tcl)["playhead"]) == pytest.approx(t)
    tcl.eval(f"olga::timeline scrub {t + 0.2}")  # scrubbing again replaces the values
    assert len(s.mixer.channels(layer=timeline.LAYER)) == len(values)
    tcl.eval('olga::say "oh"')  # a new utterance takes over ...
    assert m.playhead() == pytest.approx(0.0) and m.scrubbed is None
    run(tcl, 2.0)
    assert s.values["bilabial_occlusion"] < 1  # ... and does not return to the scrubbed pose
    assert not s.mixer.channels(layer=timeline.LAYER)


def test_slider_replaces_a_scrubbed_value(character):
    tcl = _interp(character)
    tcl.eval('olga::say "a papa"')
    run(tcl, 2.0)
    tcl.eval("olga::timeline scrub 0.2")
    tcl.eval("olga::param jaw_rotation 3")
    run(tcl, 0.05)
    assert tcl.session.values["jaw_rotation"] == pytest.approx(3)


def test_save_headless(character, tmp_path):
    from PIL import Image

    tcl = _interp(character)
    r = tcl.evaluate(f"olga::timeline save {tmp_path / 'x.png'}")
    assert r.code == 1 and "nothing has been said yet" in r.result
    tcl.eval('olga::say "a papa"')
    out = tcl.eval(f"olga::timeline save {tmp_path / 'x.png'}")
    assert Image.open(out).size == (1600, 894)
    out = tcl.eval(f"olga::timeline save {tmp_path / 'y.png'} -width 900 -height 300")
    assert Image.open(out).size == (900, 300)
    r = tcl.evaluate(f"olga::timeline save {tmp_path / 'y.jpg'}")
    assert r.code == 1 and ".png" in r.result


# ---------------------------------------------------------------------------- the panel (GUI)


def _grab(widget):
    from PIL import ImageGrab

    x, y = widget.winfo_rootx(), widget.winfo_rooty()
    return ImageGrab.grab(bbox=(x, y, x + widget.winfo_width(), y + widget.winfo_height()),
                          xdisplay=os.environ["DISPLAY"])


@pytest.mark.gui
@pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="no DISPLAY: run under xvfb-run")
def test_timeline_panel_in_the_main_window(tmp_path):
    """With ``OLGA_DOC_IMAGES=1`` the screenshot also goes to docs/images/timeline.png."""
    window = open_main_window()  # the default size: the window grows for it
    root, session, interp = window.root, window.session, window.interp
    try:
        root.event_generate("<<timeline>>", when="tail")  # Animation -> Timeline
        pump(root, 0.3)
        assert window.timeline_shown and interp.eval("dict get [olga::timeline info] shown") == "1"
        panel = window.timeline
        window.console.type_command('olga::say "a papa"')
        heads = []
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            pump(root, 0.05)
            if panel.canvas.itemcget(panel.playhead, "state") == "normal":
                heads.append(panel.canvas.coords(panel.playhead)[0])
            if not panel.model.playing() and heads:
                break
        assert panel.model.spoken.text == "a papa"
        # the playhead moved across the utterance (how often it was drawn depends on the load)
        assert len(heads) >= 2 and heads[-1] - heads[0] > 300, heads
        assert np.all(np.diff(heads) >= 0)
        shot = np.asarray(_grab(panel.canvas).convert("L"))
        assert shot.shape[0] >= 300 and shot.shape[1] > 800
        assert (shot < 128).mean() > 0.03 and (shot > 200).mean() > 0.5  # a drawn plot
        # a click scrubs: the mouth closes at the /p/
        lay = panel.model.layout(*panel.size)
        x = int(round(float(lay.x(closure_time(panel.model.spoken.utterance(),
                                                panel.model.spoken.tracks())))))
        panel.canvas.event_generate("<ButtonPress-1>", x=x, y=lay.row_top(2), when="tail")
        pump(root, 0.3)
        assert session.value("bilabial_occlusion") >= 95
        assert panel.canvas.coords(panel.playhead)[0] == pytest.approx(x, abs=2)
        # the screenshot: live speech comes part by part (sentence by sentence, the first
        # ones cut at clauses when long); once "mama" is on the timeline, catch the lips
        # closed for its first /m/
        window.console.type_command('olga::say "a papa, a baba, a mama"')
        sp, t_m = panel.model.spoken, None
        deadline = time.monotonic() + 4.0
        while time.monotonic() < deadline and (t_m is None or panel.model.playhead() < t_m):
            pump(root, 0.01)
            if t_m is None and sp.parts and sp.utterance().words[-1].text == "mama":
                t_m = closure_time(sp.utterance(), sp.tracks(), "m")
        assert sp.text == "a papa, a baba, a mama" and t_m is not None
        pump(root, 0.03)
        image = _grab(root)
        image.save(tmp_path / "timeline.png")
        if os.environ.get("OLGA_DOC_IMAGES") == "1":
            image.save(paths.DOCS / "images" / "timeline.png")
        height = root.winfo_height()
        window.command("olga::timeline hide", echo=False)
        pump(root, 0.2)
        assert not window.timeline_shown and root.winfo_height() < height
    finally:
        window.quit()
