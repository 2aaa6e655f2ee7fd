"""Tcl commands of speech: ``olga::say`` and ``olga::saying``.

Rows for the one command table, added by :func:`register` when the composition root
(``olga.toolkit.build_table``) calls it; importing this module adds nothing anywhere.  The
speech itself is the session's :class:`~olga.speech.speaker.Speaker` (``olga.speech.speaker``:
sources, requests, the last utterance, events); these commands only turn Tcl words into a
:class:`~olga.speech.speaker.Request` whose marks and end run Tcl scripts.  ``olga::stop``
(a stage command) cuts the speech through the same speaker.

``olga::say ?speech? ?-voice v? ?-rate r? ?-pitch p? ?-model rules|cohen-massaro? ?-smoothing f?
?-command script? ?-mark script? ?-ssml? ?-interrupt? ?-audio file? ?-text transcript?
?-textgrid file? ?-textfile file? ?-nofitcheck?`` returns at once (an id); ``-audio`` plays a recording
instead of a voice (``olga.speech.sources``); ``-textfile`` reads the text (or the recording's
transcript) from a UTF-8 file with the reader of ``olga say --text-file``
(``olga.speech.textfile``).  The text is
synthesised sentence by sentence (live: clause by clause, so a long first sentence does not
delay the first frame); ``-command`` runs when the last sentence has ended; a second ``say``
waits for the first; ``-interrupt`` (or ``olga::stop``) cuts in.  With ``-ssml`` (or a text
starting with ``<speak``), ``-mark script`` is called as ``script NAME`` at the time of each
``<mark name="NAME"/>``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from olga.errors import OlgaError
from olga.speech.speaker import Request, Speaker, SpeechSource, TextSource, UtteranceSource
from olga.tclbridge import quote

if TYPE_CHECKING:
    from olga.speech.sources import RecordingSource


def say(ctx, speech: str | None = None, voice: str = "en", rate: int = 175, pitch: int = 50,
        model: str = "rules", command: str | None = None, mark: str | None = None,
        marks: list | None = None, ssml: bool = False, interrupt: bool = False,
        smoothing: float | None = None, audio: str | None = None, text: str | None = None,
        textgrid: str | None = None, textfile: str | None = None,
        nofitcheck: bool = False) -> int:
    """Say the text `speech`: returns at once (an id); the sound plays and the face follows.

    `-voice` an eSpeak NG voice or language (`en`, `en-us`, `sv`, ...), or `BACKEND:VOICE`
    (`piper:en_US-joe-medium`, `piper:/path/voice.onnx`), `-rate` words per minute (eSpeak
    80-450, Piper 90-350), `-pitch` 0-100 (eSpeak), `-model` the co-articulation model.

    A recording instead of a voice: `-audio FILE -text TRANSCRIPT` (aligned with its
    transcript), `-audio FILE -textgrid FILE` (timed by a Praat TextGrid), `-audio FILE` alone
    (its phones decoded); the recording plays and is the clock.  The command returns at once:
    the recording is aligned in the background and starts when ready (the window keeps
    running meanwhile); a failure is reported on the console and `-command` is not run.
    A transcript the recording does not seem to say (its words do not fit where the alignment
    had to put them) is refused; `-nofitcheck` aligns it anyway.
    `-command` runs when
    the speech has ended.  A second `olga::say` waits for the first; `-interrupt` cuts in
    (as does `olga::stop`).  With `-ssml` (or text starting with `<speak`), `-mark script` is
    called as `script NAME` at each `<mark name="NAME"/>`.

    `-marks {NAME script ...}` runs each mark's own script when its word is spoken (and implies
    `-ssml`): `olga::say "Look at <mark name='m1'/>this oven" -marks {m1 {point right}}`.

    `-textfile FILE` reads the text from a file instead (UTF-8, with or without a byte-order
    mark; with `-audio`, the recording's transcript), for texts too long for one argument: it
    is said like any text (live sentence by sentence, the first sound after the first
    sentence; offline put on the time line at once), up to 5 000 000 characters (with
    `-audio`, 50 000).  A missing, empty or too long file, or bytes
    that are not UTF-8 (their byte offset named), are a Tcl error naming the file.  Clients of
    `olga serve` cannot name files on the server (`olga.client.Agent.say_file` reads the
    client's own file and sends its text).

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

    if textfile is not None:
        if speech is not None or text is not None:
            raise OlgaError("give the text once: as the first word, with -text or with "
                            "-textfile, not two of them")
        if audio is not None and textgrid is not None:
            raise OlgaError("-textfile gives the transcript of -audio; with -textgrid the "
                            "TextGrid times the recording: give one of them")
        text = read_textfile(textfile, ssml or marks is not None, streamed=audio is None)
    failed: RecordingSource | None = None
    if audio is not None:
        from olga.speech import sources

        if speech is not None and text is not None:
            raise OlgaError("give the transcript once: as the text or with -text")

        def on_error(message: str) -> None:
            report = getattr(ctx.interp, "background_error", None)
            if report is not None:
                report(message, f"olga::say -audio {quote(str(audio))}")

        said = text if text is not None else speech
        if nofitcheck and (said is None or textgrid is not None):
            raise OlgaError("-nofitcheck is for a recording's transcript: give -audio FILE "
                            "with -text or -textfile")
        session = ctx.require_session()
        from olga.anim.clock import ManualClock

        if session.soundtrack is None and not isinstance(session.clock, ManualClock):
            # live: aligned in a worker process, played when ready (the window runs on)
            failed = sources.RecordingSource(audio, said, textgrid, on_error,
                                             fit_check=not nofitcheck)
            source: SpeechSource = failed
        else:  # offline (a soundtrack, a manual clock): now, errors as Tcl errors
            source = UtteranceSource(sources.utterance(said, audio=audio, textgrid=textgrid,
                                                       fit_check=not nofitcheck))
    else:
        if textgrid is not None:
            raise OlgaError("-textgrid times a recording: give -audio FILE too")
        if nofitcheck:
            raise OlgaError("-nofitcheck is for a recording's transcript: give -audio FILE "
                            "with -text or -textfile")
        if speech is not None and text is not None:
            raise OlgaError("give the text once: as the first word or with -text")
        said = speech if speech is not None else text
        if said is None:
            raise OlgaError("nothing to say: give a text, or a recording with -audio FILE")
        source = TextSource(said, voice, rate, pitch, ssml)
    req = Request(source, model, smoothing,
                  on_mark=on_mark if (table or mark) else None,
                  on_end=(lambda: None if failed is not None and failed.failed else
                          ctx.run_script(command)) if command else None)
    return Speaker.of(ctx.require_session()).say(req, interrupt=interrupt)


def read_textfile(name: str, ssml: bool, streamed: bool) -> str:
    """The text of ``olga::say -textfile name``: read and checked as ``olga say --text-file``
    reads it (``olga.speech.textfile``), within the limit of the path that says it (streamed:
    ``streaming.MAX_STREAM_TEXT``; a recording's transcript: ``ssml.MAX_TEXT``); every error
    an :class:`OlgaError` naming ``-textfile name``.  Standard input is not read (the window's
    process has none to give)."""
    from olga.speech import ssml as ssml_mod
    from olga.speech import streaming, textfile

    label = f"-textfile {name}"
    if name == "-":
        raise OlgaError(f"{label}: olga::say reads no standard input; give a file name")
    limit = streaming.MAX_STREAM_TEXT if streamed else ssml_mod.MAX_TEXT
    text = textfile.read(name, limit, label=label,
                         hint="" if streamed else " (the transcript of a recording)")
    try:  # an SSML error now, naming the file, not when the speech's turn comes
        if streamed:
            streaming.check_text(text, ssml or text.lstrip().startswith("<speak"))
        else:
            ssml_mod.check_text(text, ssml)
    except ssml_mod.SpeechInputError as exc:
        raise ssml_mod.SpeechInputError(f"{label}: {exc}") from None
    return text


def saying(ctx) -> bool:
    """Whether speech is playing or waiting."""
    session = ctx.session
    return bool(session is not None and session.speaker is not None and session.speaker.saying)


SAY_SPEC = ("?speech? ?-voice v? ?-rate r? ?-pitch p? ?-model rules|cohen-massaro? "
            "?-smoothing f? ?-command script? ?-mark script? ?-marks dict? ?-ssml? ?-interrupt? "
            "?-audio file? ?-text transcript? ?-textgrid file? ?-textfile file? ?-nofitcheck?")


def register(table) -> None:
    """Add ``olga::say`` and ``olga::saying`` to ``table``."""
    table.add("olga::say", SAY_SPEC, say)
    table.add("olga::saying", "", saying)
