"""Checking what is given to speak, before any backend sees it.

Plain text: valid Unicode that encodes as UTF-8 (a command line may carry bytes that are not,
which Python keeps as lone surrogates), at most :data:`MAX_TEXT` characters.  SSML (``ssml=True``)
besides: well-formed XML without a document type (no entities to expand), at most
:data:`MAX_DEPTH` levels of elements and :data:`MAX_ELEMENTS` elements (a fragment without a
``<speak>`` root is read as its content), and bounded sizes where SSML gives them: ``<break time>`` at most :data:`MAX_BREAK` seconds
(and a known ``strength``), ``<prosody>`` rates and pitches within sensible percentages.  Every
problem is a :class:`SpeechInputError` naming the place (line and column for SSML).

Units: seconds.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

from olga.errors import OlgaError

#: characters of text (about 45 minutes of speech at the default rate)
MAX_TEXT = 50_000
#: seconds of one ``<break>``
MAX_BREAK = 10.0
#: nesting of SSML elements
MAX_DEPTH = 32
#: elements in one SSML document
MAX_ELEMENTS = 10_000
#: percent: ``<prosody rate>`` and ``pitch`` / ``volume`` changes
MAX_PERCENT = 400.0

STRENGTHS = ("none", "x-weak", "weak", "medium", "strong", "x-strong")
_TIME = re.compile(r"\s*(\d+(?:\.\d+)?|\.\d+)\s*(ms|s)\s*", re.ASCII)
_PERCENT = re.compile(r"\s*([-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?)\s*%\s*", re.ASCII)
_WORDS = {"rate": ("x-slow", "slow", "medium", "fast", "x-fast", "default"),
          "pitch": ("x-low", "low", "medium", "high", "x-high", "default"),
          "volume": ("silent", "x-soft", "soft", "medium", "loud", "x-loud", "default")}


class SpeechInputError(OlgaError, ValueError):
    """Text or SSML that cannot be spoken."""


def check_text(text: str, ssml: bool = False) -> str:
    """``text`` if it can be spoken; else a :class:`SpeechInputError` saying why and where."""
    if not isinstance(text, str):
        raise SpeechInputError(f"the text to speak must be a string, got {type(text).__name__}")
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as exc:
        bad = text[exc.start]
        raw = f"byte 0x{ord(bad) - 0xDC00:02x}" if 0xDC80 <= ord(bad) <= 0xDCFF else repr(bad)
        raise SpeechInputError(f"the text is not valid UTF-8 ({raw} at character {exc.start + 1})"
                               ) from None
    if len(text) > MAX_TEXT:
        raise SpeechInputError(f"the text has {len(text)} characters; at most {MAX_TEXT} are "
                               "spoken at once (split it)")
    if ssml:
        check_ssml(text)
    return text


def check_ssml(text: str) -> None:
    if re.search(r"<!\s*(DOCTYPE|ENTITY)", text, re.IGNORECASE):
        raise SpeechInputError("SSML: document types and entities are not allowed")
    # a fragment ("one <mark name='a'/> two") is read as the content of a <speak> element
    whole = re.match(r"\s*(<\?xml[^>]*\?>\s*)?<speak[\s>/]", text) is not None
    try:
        root = ET.fromstring(text if whole else f"<speak>{text}</speak>")
    except ET.ParseError as exc:
        line, column = exc.position
        if not whole and line == 1:
            column -= len("<speak>")
        raise SpeechInputError(f"SSML line {line}, column {max(column, 0) + 1}: not well-formed "
                               f"XML ({str(exc).split(':')[0]})") from None
    count = 0
    stack = [(root, 1)]
    while stack:
        el, depth = stack.pop()
        count += 1
        if depth > MAX_DEPTH:
            raise SpeechInputError(f"SSML: elements nested deeper than {MAX_DEPTH} levels")
        if count > MAX_ELEMENTS:
            raise SpeechInputError(f"SSML: more than {MAX_ELEMENTS} elements")
        tag = _local(el.tag)
        try:
            if tag == "break":
                _check_break(el)
            elif tag == "prosody":
                _check_prosody(el)
        except SpeechInputError as exc:
            at = _line_of(text, tag, el.attrib)
            where = f"SSML line {at}: " if at else "SSML "
            raise SpeechInputError(where + str(exc).removeprefix("SSML ")) from None
        stack.extend((child, depth + 1) for child in el)


def _line_of(text: str, tag: str, attrib: dict) -> int | None:
    """The line of the first ``<tag ...>`` in ``text`` with these attribute values (for an
    error's place: ElementTree keeps no line numbers)."""
    for m in re.finditer(rf"<(?:[\w.-]+:)?{re.escape(tag)}\b[^>]*>", text):
        if all(re.search(rf"\b{re.escape(k.rsplit('}', 1)[-1])}\s*=\s*(['\"]){re.escape(v)}\1",
                         m[0]) for k, v in attrib.items()):
            return text.count("\n", 0, m.start()) + 1
    return None


def spoken_text(text: str) -> str:
    """The words of an SSML text without its markup (a recording's transcript given as SSML:
    ``olga say --audio take.wav --ssml --text "<speak>...</speak>"``): the text of every
    element, ``<sub alias="...">``'s alias instead of its content; checked as
    :func:`check_ssml` does."""
    check_ssml(text)
    whole = re.match(r"\s*(<\?xml[^>]*\?>\s*)?<speak[\s>/]", text) is not None
    root = ET.fromstring(text if whole else f"<speak>{text}</speak>")
    out: list[str] = []

    def walk(el) -> None:
        if _local(el.tag) == "sub" and el.get("alias") is not None:
            out.append(el.get("alias") or "")
        else:
            out.append(el.text or "")
            for child in el:
                walk(child)
        out.append(el.tail or "")

    walk(root)
    return " ".join(p for p in out if p.strip())


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _check_break(el) -> None:
    strength = el.get("strength")
    if strength is not None and strength not in STRENGTHS:
        raise SpeechInputError(f'SSML <break strength="{strength[:40]}">: must be one of '
                               f"{', '.join(STRENGTHS)}")
    time = el.get("time")
    if time is None:
        return
    m = _TIME.fullmatch(time)
    if not m:
        raise SpeechInputError(f'SSML <break time="{time[:40]}">: expected a duration such as '
                               '"500ms" or "1.5s"')
    seconds = float(m[1]) / (1000.0 if m[2] == "ms" else 1.0)
    if seconds > MAX_BREAK:
        raise SpeechInputError(f'SSML <break time="{time[:40]}">: at most {MAX_BREAK:g} s')


def _check_prosody(el) -> None:
    for attr, words in _WORDS.items():
        value = el.get(attr)
        if value is None or value.strip() in words:
            continue
        m = _PERCENT.fullmatch(value)
        number = m[1] if m else value.strip().rstrip("Hz").rstrip("st").rstrip("dB")
        try:
            x = float(number)
        except ValueError:
            raise SpeechInputError(f'SSML <prosody {attr}="{value[:40]}">: expected a '
                                   f"percentage or one of {', '.join(words)}") from None
        if not abs(x) <= MAX_PERCENT:  # NaN too
            raise SpeechInputError(f'SSML <prosody {attr}="{value[:40]}">: at most '
                                   f"{MAX_PERCENT:g} either way")
