"""Tcl commands of speech: ``olga::say`` and ``olga::saying``.

Rows for the one command table, added by :func:`register` when the composition root
(``olga.toolkit.build_table``) calls it; importing this module adds nothing anywhere.  The
speech itself is the session's :class:`~olga.speech.speaker.Speaker` (``olga.speech.speaker``:
sources, requests, the last utterance, events); these commands only turn Tcl words into a
:class:`~olga.speech.speaker.Request` whose marks and end run Tcl scripts.  ``olga::stop``
(a stage command) cuts the speech through the same speaker.

``olga::say text ?-voice v? ?-rate r? ?-pitch p? ?-model rules|cohen-massaro? ?-smoothing f?
?-command script? ?-mark script? ?-ssml? ?-interrupt?`` returns at once (an id).  The text is
synthesised sentence by sentence (live: clause by clause, so a long first sentence does not
delay the first frame); ``-command`` runs when the last sentence has ended; a second ``say``
waits for the first; ``-interrupt`` (or ``olga::stop``) cuts in.  With ``-ssml`` (or a text
starting with ``<speak``), ``-mark script`` is called as ``script NAME`` at the time of each
``<mark name="NAME"/>``.
"""

from __future__ import annotations

from olga.errors import OlgaError
from olga.speech.speaker import Request, Speaker, TextSource
from olga.tclbridge import quote


def say(ctx, text: str, voice: str = "en", rate: int = 175, pitch: int = 50,
        model: str = "rules", command: str | None = None, mark: str | None = None,
        marks: list | None = None, ssml: bool = False, interrupt: bool = False,
        smoothing: float | None = None) -> int:
    """Say `text`: returns at once (an id); the sound plays and the face follows.

    `-voice` an eSpeak NG voice or language (`en`, `en-us`, `sv`, ...), `-rate` words per
    minute (80-450), `-pitch` 0-100, `-model` the co-articulation model.  `-command` runs when
    the speech has ended.  A second `olga::say` waits for the first; `-interrupt` cuts in
    (as does `olga::stop`).  With `-ssml` (or text starting with `<speak`), `-mark script` is
    called as `script NAME` at each `<mark name="NAME"/>`.

    `-marks {NAME script ...}` runs each mark's own script when its word is spoken (and implies
    `-ssml`): `olga::say "Look at <mark name='m1'/>this oven" -marks {m1 {point right}}`.

    `-smoothing f` is the co-articulation control (0.25-4, default 1 from
    `olga/speech/tables/rules.json`): it scales the time constants of jaw, lip shape and
    tongue (above 1: smoother, fewer short movements); lip and labiodental closures keep their
    timing and always close.
    """
    ctx.require()
    table: dict[str, str] = {}
    if marks is not None:
        if len(marks) % 2:
            raise OlgaError(f"-marks is a list of mark-name and script pairs, got {len(marks)} words")
        table = {str(marks[i]): str(marks[i + 1]) for i in range(0, len(marks), 2)}
        ssml = True

    def on_mark(name: str) -> None:
        if name in table:  # -marks: the mark's own script
            ctx.run_script(table[name])
        if mark:
            ctx.run_script(f"{mark} {quote(name)}")

    req = Request(TextSource(text, voice, rate, pitch, ssml), model, smoothing,
                  on_mark=on_mark if (table or mark) else None,
                  on_end=(lambda: ctx.run_script(command)) if command else None)
    return Speaker.of(ctx.require_session()).say(req, interrupt=interrupt)


def saying(ctx) -> bool:
    """Whether speech is playing or waiting."""
    session = ctx.session
    return bool(session is not None and session.speaker is not None and session.speaker.saying)


SAY_SPEC = ("text ?-voice v? ?-rate r? ?-pitch p? ?-model rules|cohen-massaro? "
            "?-smoothing f? ?-command script? ?-mark script? ?-marks dict? ?-ssml? ?-interrupt?")


def register(table) -> None:
    """Add ``olga::say`` and ``olga::saying`` to ``table``."""
    table.add("olga::say", SAY_SPEC, say)
    table.add("olga::saying", "", saying)
