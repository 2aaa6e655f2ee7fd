"""Cutting a long text into sentences, the unit a long text is synthesised and streamed in.

:func:`split` returns :class:`Piece` s (their text and where they are in the whole) that cover
the text in order; each is spoken on its own (``olga.speech.streaming``), so a text of any
length is held in memory one sentence at a time.

Where a sentence ends (plain text):

- at ``.``, ``!``, ``?``, ``…`` (runs of them, ``?!``, ``...``), with any closing quotes or
  brackets after it, followed by white space and then a word that does not start in lower
  case (``"He left... and came back"`` is one sentence);
- not after an abbreviation that is followed by a name or a number (:data:`TITLES`: ``Dr.``,
  ``Mr.``, ``No.``, ``Fig.``, ``vs.`` ...), not after other known abbreviations
  (:data:`ABBREVIATIONS`: ``e.g.``, ``etc.``, ``approx.`` ...) unless the next word starts a
  new sentence in upper case after one that may end one (``etc.``), not after an initial
  (``J. R. R. Tolkien``), never inside a number (``3.14``, ``1,000.5``: no white space);
- always at a blank line (a paragraph) and at the end of the text.

A sentence longer than ``max_chars`` (a list without full stops, a transcript without
punctuation) is cut at its last clause end (``,`` ``;`` ``:`` ``—`` followed by white space)
before the limit, else at its last white space, else (one giant word) at the limit.

SSML (``ssml=True``): sentences are found in the text between the tags; ``</s>`` and ``</p>``
end one too.  Each piece is an SSML document of its own: the ``<speak>`` start tag of the
whole (if it had one) and the elements open at the cut (``<prosody>``, ``<voice>`` ...) are
opened again at its start and closed at its end, so marks, breaks and prosody stay where they
were.  Units: characters (offsets into the text given).
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass

#: characters a piece may have before it is cut at a clause or word (about 25 s of speech)
MAX_CHARS = 400

#: abbreviations that stand before a name or a number: never the end of a sentence
TITLES = frozenset("""
mr mrs ms mx dr prof sr jr st mt ft rev gen col lt sgt capt cpt cmdr adm gov sen rep pres hon
fr br sra srta mme mlle messrs no nos nr vol vols fig figs eq eqs ch chap sec sect art pp pg
p op vs v cf al ca approx dept univ jan feb mar apr jun jul aug sep sept oct nov dec
""".split())
#: other abbreviations: the end of a sentence only if a capitalised word follows
ABBREVIATIONS = frozenset("""
etc eg e.g ie i.e viz resp incl excl esp inc ltd co corp bros est min max ave blvd rd
a.m p.m am pm ph.d phd u.s u.k u.n e.u
""".split())

_END = re.compile(r"""([.!?\u2026]+)(["'\u2019\u201d\u00bb)\]]*)(\s+|$)""")
_PARAGRAPH = re.compile(r"\n[ \t\r\f\v]*\n\s*")
_CLAUSE = re.compile(r"[,;:\u2014\u2013](?=\s)|\s[\u2014\u2013-](?=\s)")


@dataclass(frozen=True)
class Piece:
    """One sentence (or a cut of a long one): ``text`` to speak (for SSML: a document of its
    own), ``start``/``end`` its place in the whole text (characters)."""

    text: str
    start: int
    end: int


def _ends_here(text: str, m: re.Match) -> bool:
    """Whether the punctuation matched by ``m`` (of :data:`_END`) ends a sentence."""
    after = m.end()
    if after >= len(text):
        return True
    nxt = text[after]
    if "\n" in m.group(3) and _PARAGRAPH.match(text, m.start(3)) is not None:
        return True
    if nxt.islower():
        return False
    if m.group(1) != ".":
        return True  # ! ? ... followed by a capital, a digit, a quote: a new sentence
    end = i = m.start(1)
    while i > 0 and end - i < 64 and not text[i - 1].isspace():
        i -= 1
    if i == end:
        return True
    word = text[i:end].lstrip("\"'(\u201c\u2018[\u00ab").lower()
    if word in TITLES:
        return False
    if len(word) == 1 and word.isalpha():
        return False  # an initial: J. R. R. Tolkien
    if word in ABBREVIATIONS:
        return nxt.isupper() and word in ("etc", "inc", "ltd", "co", "corp", "bros", "est", "u.s",
                                          "u.k", "u.n", "e.u", "am", "pm", "a.m", "p.m")
    if re.fullmatch(r"(?:[a-z]\.)+[a-z]", word):
        return nxt.isupper()  # dotted initials (U.S.A.) end a sentence before a capital
    return True


def _sentence_cuts(text: str) -> list[int]:
    """Offsets where a sentence ends in plain ``text`` (after its trailing white space)."""
    cuts = []
    for m in _END.finditer(text):
        if _ends_here(text, m):
            cuts.append(m.end())
    for m in _PARAGRAPH.finditer(text):
        cuts.append(m.end())
    return sorted(set(c for c in cuts if 0 < c < len(text)))


def _long_cuts(text: str, lo: int, hi: int, max_chars: int) -> list[int]:
    """Cuts inside ``text[lo:hi]`` that leave no piece longer than ``max_chars``: the last
    clause end before the limit, else the last white space, else the limit itself."""
    cuts = []
    while hi - lo > max_chars:
        window = text[lo:lo + max_chars + 1]
        cut = None
        clauses = [m.end() for m in _CLAUSE.finditer(window) if m.end() > max_chars // 4]
        if clauses:
            cut = clauses[-1]
        else:
            spaces = [m.start() for m in re.finditer(r"\s", window) if m.start() > 0]
            cut = spaces[-1] if spaces else max_chars
        ws = re.match(r"\s*", text[lo + cut:hi])
        cut += ws.end() if ws else 0
        lo += cut
        cuts.append(lo)
    return cuts


def _plain_cuts(text: str, max_chars: int) -> list[int]:
    cuts = _sentence_cuts(text)
    out = []
    for lo, hi in zip([0, *cuts], [*cuts, len(text)], strict=True):
        out += _long_cuts(text, lo, hi, max_chars)
        out.append(hi)
    return [c for c in out if 0 < c < len(text)]


def split(text: str, ssml: bool = False, max_chars: int = MAX_CHARS) -> list[Piece]:
    """The sentences of ``text`` in order (see the module docstring); pieces that are only
    white space (or, in SSML, only tags without text) are left out, except that a text with
    nothing to say gives one piece (so the caller's "nothing to say" error names it)."""
    if max_chars < 20:
        raise ValueError(f"max_chars must be at least 20, got {max_chars}")
    if ssml:
        return _split_ssml(text, max_chars)
    bounds = [0, *_plain_cuts(text, max_chars), len(text)]
    pieces = [Piece(text[a:b], a, b) for a, b in zip(bounds, bounds[1:], strict=False)
              if text[a:b].strip()]
    return pieces or [Piece(text, 0, len(text))]


def iter_split(text: str, ssml: bool = False, max_chars: int = MAX_CHARS,
               block: int = 4096) -> Iterator[Piece]:
    """:func:`split` piece by piece, reading the text ``block`` characters at a time, so the
    first sentence of a long text is ready at once (what the live path speaks first).  The
    same pieces as :func:`split` (a cut depends only on the characters around it); SSML is
    split whole."""
    if ssml or len(text) <= block:
        yield from split(text, ssml=ssml, max_chars=max_chars)
        return
    block = max(block, 4 * max_chars)
    pos = 0
    given = False
    while pos < len(text):
        end = min(len(text), pos + block)
        chunk = text[pos:end]
        cuts = _plain_cuts(chunk, max_chars)
        if end < len(text):
            # the stretch after the last cut may go on in the next block: read it again there
            cuts = cuts[:-1] if len(cuts) > 1 else cuts
            stop = cuts[-1] if cuts else len(chunk)
        else:
            stop = len(chunk)
        bounds = [0, *[c for c in cuts if c < stop], stop]
        for a, b in zip(bounds, bounds[1:], strict=False):
            if chunk[a:b].strip():
                given = True
                yield Piece(chunk[a:b], pos + a, pos + b)
        pos += stop
    if not given:
        yield Piece(text, 0, len(text))


# -- SSML ---------------------------------------------------------------------------------------

_TAG = re.compile(r"<(/?)([A-Za-z_][\w:.-]*)([^>]*?)(/?)>|<!--.*?-->|<\?.*?\?>", re.DOTALL)


def _split_ssml(doc: str, max_chars: int) -> list[Piece]:
    # the text between the tags, with a map back into the document
    plain: list[str] = []
    where: list[int] = []  # plain index -> document index
    tags = []  # (doc start, doc end, closing, name, self-closing, plain index)
    pos = 0
    for m in _TAG.finditer(doc):
        run = doc[pos:m.start()]
        plain.append(run)
        where.extend(range(pos, m.start()))
        if m.group(2):
            tags.append((m.start(), m.end(), bool(m.group(1)), m.group(2), bool(m.group(4)),
                         len(where)))
        pos = m.end()
    plain.append(doc[pos:])
    where.extend(range(pos, len(doc)))
    where.append(len(doc))
    flat = "".join(plain)
    speak = next((t for t in tags if t[3].split(":")[-1] == "speak" and not t[2]), None)
    # cut points in the document: sentence ends in the text, and the ends of <s> and <p>
    cut_at = {where[c - 1] + 1 for c in _plain_cuts(flat, max_chars)}
    cut_at |= {t[1] for t in tags if t[2] and t[3].split(":")[-1] in ("s", "p")}
    body_lo = speak[1] if speak else 0
    close_speak = next((t for t in reversed(tags) if t[2] and t[3].split(":")[-1] == "speak"),
                       None)
    body_hi = close_speak[0] if close_speak else len(doc)
    cuts = sorted(c for c in cut_at if body_lo < c < body_hi)
    # the elements open at each cut (outside <speak>)
    pieces: list[Piece] = []
    stack: list[tuple[str, str]] = []  # (name, start tag)
    ti = 0
    lo = body_lo
    opened: list[tuple[str, str]] = []
    for hi in [*cuts, body_hi]:
        # elements opened or closed between lo and hi
        while ti < len(tags) and tags[ti][0] < hi:
            start, end, closing, name, selfclose, _ = tags[ti]
            if start >= lo and tags[ti] is not speak and tags[ti] is not close_speak:
                if closing:
                    if stack and stack[-1][0] == name:
                        stack.pop()
                elif not selfclose:
                    stack.append((name, doc[start:end]))
            ti += 1
        body = doc[lo:hi]
        text_of = re.sub(r"<[^>]*>", "", body)
        if text_of.strip() or re.search(r"<mark\b|<break\b", body):
            head = (doc[speak[0]:speak[1]] if speak else "") + "".join(t for _, t in opened)
            tail = "".join(f"</{n}>" for n, _ in reversed(stack)) + ("</speak>" if speak else "")
            pieces.append(Piece(head + body + tail, lo, hi))
        # (a stretch with only closing tags says nothing: the tails close those elements)
        lo = hi
        opened = list(stack)
    return pieces or [Piece(doc, 0, len(doc))]
