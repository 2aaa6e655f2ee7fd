"""Parsing a BML 1.0 block into data, checking everything that can be checked without the
stage.  Errors name the element (with its id) and the attribute: ``BMLError``.

The XML parser is the standard library's (expat) with DTDs refused outright, so entity
expansion ("billion laughs") and external entities cannot happen; blocks are at most 1 MiB.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

from olga.bml import NAMESPACE
from olga.errors import OlgaError

MAX_BLOCK = 1 << 20
SYNC_POINTS = ("start", "ready", "strokeStart", "stroke", "strokeEnd", "relax", "end")
COMPOSITIONS = ("MERGE", "APPEND", "REPLACE")
BEHAVIOURS = ("speech", "gesture", "head", "gaze", "faceLexeme", "face", "posture", "pointing")
#: core elements Olga does not realise (a warning, the rest of the block goes on)
UNREALISED = ("locomotion",)
_ID = re.compile(r"[A-Za-z_][A-Za-z0-9_.-]*\Z")
_REF = re.compile(r"\s*(?:(?P<a>[A-Za-z_][\w.-]*):)?(?P<b>[A-Za-z_][\w.-]*):(?P<s>[A-Za-z_][\w-]*)"
                  r"\s*(?:(?P<sign>[+-])\s*(?P<off>\d+(?:\.\d*)?(?:[eE][+-]?\d+)?|\.\d+))?\s*\Z")
_NUM = re.compile(r"\s*[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?\s*\Z")


class BMLError(OlgaError):
    """A block that cannot be realised; nothing of it was started."""


@dataclass(frozen=True)
class Ref:
    """A time: ``behaviour:sync + offset`` (``block`` set for another block's), or a number
    of seconds after the block's start (``behaviour`` None)."""

    behaviour: str | None
    sync: str | None
    offset: float = 0.0
    block: str | None = None

    def __str__(self) -> str:
        if self.behaviour is None:
            return f"{self.offset:g}"
        head = f"{self.block}:" if self.block else ""
        off = f"{self.offset:+g}" if self.offset else ""
        return f"{head}{self.behaviour}:{self.sync}{off}"


@dataclass
class Behaviour:
    kind: str  # speech gesture head gaze faceLexeme posture pointing
    id: str
    attrs: dict[str, str]
    constraints: dict[str, Ref] = field(default_factory=dict)  # own sync point -> time
    text: str = ""  # speech: SSML body with <mark/> for each sync
    syncs: list[str] = field(default_factory=list)  # speech: sync ids in order
    parts: list[tuple[str, str]] = field(default_factory=list)  # posture: (part, lexeme)

    def where(self, attr: str | None = None) -> str:
        tail = f", attribute {attr}" if attr else ""
        return f'<{self.kind} id="{self.id}">{tail}'


@dataclass
class Constraint:
    """One ``<synchronize>``, ``<before>`` or ``<after>`` of a ``<constraint>``: the refs."""

    kind: str  # synchronize | before | after
    ref: Ref | None
    refs: list[Ref]
    where: str


@dataclass
class Block:
    id: str
    composition: str
    behaviours: list[Behaviour]
    constraints: list[Constraint]
    warnings: list[str]
    character: str | None = None

    def get(self, ident: str) -> Behaviour | None:
        return next((b for b in self.behaviours if b.id == ident), None)


def _local(tag: str) -> tuple[str | None, str]:
    if tag.startswith("{"):
        ns, _, name = tag[1:].partition("}")
        return ns, name
    return None, tag


def parse_ref(text: str, where: str) -> Ref:
    """``s1:tm1``, ``s1:end+0.5``, ``block2:g1:stroke-0.2`` or seconds (``1.5``)."""
    if _NUM.match(text):
        value = float(text)
        if not math.isfinite(value) or value < 0 or value > 3600:
            raise BMLError(f"{where}: {text!r} is not a time within 0..3600 s")
        return Ref(None, None, value)
    m = _REF.match(text)
    if not m:
        raise BMLError(f'{where}: "{text}" is not a sync reference (behaviourId:syncId, '
                       "optionally +/- seconds, or seconds from the block's start)")
    off = float(m["off"]) * (-1 if m["sign"] == "-" else 1) if m["off"] else 0.0
    if not math.isfinite(off) or abs(off) > 3600:
        raise BMLError(f"{where}: offset {m['off']!r} is not within 3600 s")
    return Ref(m["b"], m["s"], off, m["a"])


def parse(text: str) -> Block:
    """A :class:`Block` from BML text; :class:`BMLError` naming what is wrong."""
    if not isinstance(text, str):
        raise BMLError("BML must be text")
    if len(text) > MAX_BLOCK:
        raise BMLError(f"a BML block may be {MAX_BLOCK} characters long, this one is {len(text)}")
    if re.search(r"<!\s*(DOCTYPE|ENTITY)", text, re.IGNORECASE):
        raise BMLError("DTDs and entity declarations are not allowed in BML")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise BMLError(f"BML is not well-formed XML: {exc}") from None
    ns, name = _local(root.tag)
    if name != "bml":
        raise BMLError(f"the root element must be <bml>, got <{name}>")
    if ns not in (None, NAMESPACE):
        raise BMLError(f"<bml> is in namespace {ns!r}, expected {NAMESPACE!r}")
    ident = root.get("id")
    if not ident:
        raise BMLError("<bml>: attribute id is missing")
    if not _ID.match(ident):
        raise BMLError(f'<bml>, attribute id: "{ident}" is not an id (letters, digits, _ . -)')
    composition = root.get("composition", "MERGE").upper()
    if composition not in COMPOSITIONS:
        raise BMLError(f'<bml id="{ident}">, attribute composition: "{root.get("composition")}"'
                       f" must be {', '.join(COMPOSITIONS)}")
    block = Block(ident, composition, [], [], [], root.get("characterId"))
    seen: set[str] = set()
    for el in root:
        ns, name = _local(el.tag)
        if ns not in (None, NAMESPACE):
            block.warnings.append(f"<{name}> of namespace {ns}: an extension Olga does not "
                                  "know, ignored")
            continue
        if name == "constraint":
            block.constraints += _constraint(el, ident)
            continue
        if name in UNREALISED:
            block.warnings.append(f"<{name}>: not realised (Olga has no legs)")
            continue
        if name not in BEHAVIOURS:
            raise BMLError(f'<bml id="{ident}">: <{name}> is not a BML 1.0 behaviour (known: '
                           f"{', '.join(BEHAVIOURS)}, constraint)")
        bid = el.get("id")
        if not bid:
            raise BMLError(f"<{name}> (behaviour {len(block.behaviours) + 1} of block "
                           f"{ident}): attribute id is missing")
        if not _ID.match(bid):
            raise BMLError(f'<{name}>, attribute id: "{bid}" is not an id (letters, digits, _ . -)')
        if bid in seen:
            raise BMLError(f'<{name} id="{bid}">, attribute id: used twice in block {ident}')
        seen.add(bid)
        kind = "faceLexeme" if name == "face" else name
        b = Behaviour(kind, bid, {k: v for k, v in el.attrib.items() if "}" not in k})
        for sp in SYNC_POINTS:
            if sp in b.attrs:
                b.constraints[sp] = parse_ref(b.attrs[sp], b.where(sp))
        if kind == "speech":
            _speech(el, b, ident)
        if kind == "posture":
            for child in el:
                cname = _local(child.tag)[1]
                if cname == "pose":
                    part = child.get("part", "").upper()
                    lex = child.get("lexeme", "").upper()
                    if not part or not lex:
                        raise BMLError(f"{b.where()}: <pose> needs attributes part and lexeme")
                    b.parts.append((part, lex))
                elif cname == "stance":
                    b.parts.append(("STANCE", child.get("type", "").upper()))
        block.behaviours.append(b)
    if not block.behaviours:
        block.warnings.append(f"block {ident} has no behaviour")
    return block


def _speech(el, b: Behaviour, block_id: str) -> None:
    from xml.sax.saxutils import escape

    texts = [c for c in el if _local(c.tag)[1] == "text"]
    if len(texts) != 1:
        raise BMLError(f"{b.where()}: a speech has one <text>, got {len(texts)}")
    t = texts[0]
    pieces = [escape(t.text or "")]
    for child in t:
        cname = _local(child.tag)[1]
        if cname != "sync":
            raise BMLError(f"{b.where()}: <{cname}> inside <text>: only <sync id=.../> may be")
        sid = child.get("id")
        if not sid or not _ID.match(sid):
            raise BMLError(f"{b.where()}: <sync>, attribute id: missing or not an id")
        if sid in b.syncs or sid in SYNC_POINTS:
            raise BMLError(f'{b.where()}: <sync id="{sid}">, attribute id: used twice (or '
                           "a standard sync point's name)")
        b.syncs.append(sid)
        pieces.append(f'<mark name="{block_id}:{b.id}:{sid}"/>')
        pieces.append(escape(child.tail or ""))
    body = "".join(pieces)
    if not re.sub(r"<[^>]*>", "", body).strip():
        raise BMLError(f"{b.where()}: the <text> is empty")
    b.text = body
    for sp in b.constraints:
        if sp != "start":
            raise BMLError(f"{b.where(sp)}: a speech can be constrained by its start only "
                           "(its other sync points follow from the text)")


def _constraint(el, block_id: str) -> list[Constraint]:
    cid = el.get("id", "?")
    out = []
    for child in el:
        kind = _local(child.tag)[1]
        where = f'<constraint id="{cid}">: <{kind}>'
        if kind not in ("synchronize", "before", "after"):
            raise BMLError(f"{where} is not a constraint (synchronize, before, after)")
        ref = parse_ref(child.get("ref"), f"{where}, attribute ref") if child.get("ref") else None
        refs = []
        for s in child:
            if _local(s.tag)[1] != "sync" or not s.get("ref"):
                raise BMLError(f"{where}: its children are <sync ref=.../>")
            refs.append(parse_ref(s.get("ref"), f"{where}: <sync>, attribute ref"))
        if kind != "synchronize" and ref is None:
            raise BMLError(f"{where}: attribute ref is missing")
        if len(refs) + (ref is not None) < 2:
            raise BMLError(f"{where}: needs at least two sync points")
        out.append(Constraint(kind, ref, refs, where))
    return out
