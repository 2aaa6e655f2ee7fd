"""Understanding questions about the ovens and answering them.

:func:`understand` turns a question (typed, or the words PocketSphinx recognised) into a frame:
``intent`` and slots (``ovens`` named, ``deixis`` for "it", "this one", "that one").
:class:`Dialogue` keeps the state: the history of frames and answers, the oven in focus (the
last one mentioned, or the one clicked), and answers each frame as text with SSML marks
(``<mark name='oven3'/>`` before each oven's name, where Olga looks and points at it).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from olga.demos.microwave.ovens import BY_KEY, BY_NAME, OVENS, Oven

INTENTS = ("cheapest", "most_expensive", "most_powerful", "least_powerful", "biggest",
           "smallest", "price", "power", "size", "defrost", "grill", "convection", "compare",
           "describe", "greet", "help", "unknown")

#: (intent, patterns) in the order tried; a pattern is a regular expression on the words
RULES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("compare", (r"\bcompare\b", r"\bdifference between\b", r"\bversus\b")),
    ("cheapest", (r"\bcheapest\b", r"\bleast expensive\b", r"\bcosts? the least\b",
                  r"\blowest price\b")),
    ("most_expensive", (r"\bmost expensive\b", r"\bcosts? the most\b", r"\bhighest price\b",
                        r"\bdearest\b")),
    ("most_powerful", (r"\bmost powerful\b", r"\bmost power\b", r"\bstrongest\b",
                       r"\bmost watts\b")),
    ("least_powerful", (r"\bleast powerful\b", r"\bweakest\b", r"\bleast power\b")),
    ("biggest", (r"\bbiggest\b", r"\blargest\b", r"\bmost space\b", r"\bmost room\b")),
    ("smallest", (r"\bsmallest\b", r"\bleast space\b")),
    ("defrost", (r"\bdefrost", r"\bthaw\b")),
    ("grill", (r"\bgrill\b",)),
    ("convection", (r"\bconvection\b", r"\bbake\b", r"\bfan oven\b")),
    ("price", (r"\bhow much\b", r"\bprice\b", r"\bcost\b", r"\bexpensive\b")),
    ("power", (r"\bhow powerful\b", r"\bpower\b", r"\bwatts?\b")),
    ("size", (r"\bhow big\b", r"\bvolume\b", r"\bsize\b", r"\bhow large\b", r"\blitres?\b",
              r"\bliters?\b", r"\bcapacity\b")),
    ("describe", (r"\btell me about\b", r"\bdescribe\b", r"\bwhat about\b",
                  r"\bwhat is the\b", r"\bwhat's the\b")),
    ("help", (r"\bwhat can you\b", r"\bhelp\b", r"\bwhat can i ask\b")),
    ("greet", (r"^(hello|hi|good morning|good afternoon)\b",)),
)
DEIXIS = r"\b(it|this one|that one|this|that|the one)\b"


@dataclass
class Frame:
    intent: str
    ovens: list[str] = field(default_factory=list)  # keys, in the order named
    deixis: bool = False
    text: str = ""


def normalise(text: str) -> str:
    t = text.lower().replace("'s", " is").replace("’s", " is")
    return " ".join(re.findall(r"[a-z0-9]+", t))


def understand(text: str) -> Frame:
    """The frame of a question."""
    t = normalise(text)
    ovens = []
    for word in t.split():
        if word in BY_NAME and BY_NAME[word].key not in ovens:
            ovens.append(BY_NAME[word].key)
    intent = "unknown"
    for name, patterns in RULES:
        if any(re.search(p, t) for p in patterns):
            intent = name
            break
    if intent == "unknown" and ovens:
        intent = "describe"
    return Frame(intent, ovens, bool(re.search(DEIXIS, t)), text)


def _capitalise(text: str) -> str:
    """The first letter of each sentence in capitals (marks skipped)."""
    out, start = [], True
    for piece in re.split(r"(<[^>]+>)", text):
        if piece.startswith("<"):
            out.append(piece)
            continue
        chars = list(piece)
        for i, c in enumerate(chars):
            if start and c.isalpha():
                chars[i] = c.upper()
                start = False
            elif c in ".?!":
                start = True
        out.append("".join(chars))
    return "".join(out)


def _named(o: Oven) -> str:
    return f"<mark name='{o.key}'/>the {o.name}"


@dataclass
class Answer:
    text: str  # SSML body (marks where Olga points)
    ovens: list[str]  # the ovens it is about, in the order mentioned
    frame: Frame

    @property
    def plain(self) -> str:
        return re.sub(r"<[^>]+>", "", self.text)


class Dialogue:
    """The dialogue state and the answers."""

    def __init__(self):
        self.focus: str | None = None  # the oven "it" refers to
        self.history: list[tuple[Frame, Answer]] = []

    def click(self, key: str) -> Answer:
        """The user clicked an oven: it is in focus, and Olga describes it."""
        self.focus = key
        return self.answer(Frame("describe", [key], True, f"(clicked {BY_KEY[key].name})"))

    def ask(self, text: str) -> Answer:
        return self.answer(understand(text))

    def _resolve(self, frame: Frame) -> list[str]:
        if frame.ovens:
            return frame.ovens
        if self.focus is not None:
            return [self.focus]
        return []

    def answer(self, frame: Frame) -> Answer:
        a = self._answer(frame)
        a.text = _capitalise(a.text)
        if a.ovens:
            self.focus = a.ovens[-1]
        self.history.append((frame, a))
        return a

    def _answer(self, f: Frame) -> Answer:
        superl = {
            "cheapest": (min, "price", "The cheapest is {o}, at {v} euros."),
            "most_expensive": (max, "price", "The most expensive is {o}, at {v} euros."),
            "most_powerful": (max, "power", "The most powerful is {o}, with {v} watts."),
            "least_powerful": (min, "power", "The least powerful is {o}, with {v} watts."),
            "biggest": (max, "volume", "The biggest is {o}, with {v} litres inside."),
            "smallest": (min, "volume", "The smallest is {o}, with {v} litres."),
        }
        if f.intent in superl:
            pick, attr, text = superl[f.intent]
            o = pick(OVENS, key=lambda x: getattr(x, attr))
            return Answer(text.format(o=_named(o), v=getattr(o, attr)), [o.key], f)
        if f.intent == "greet":
            return Answer("Hello! Ask me about these microwave ovens: which is the cheapest, "
                          "how big one is, or click one.", [], f)
        if f.intent in ("help", "unknown"):
            lead = "Sorry, I did not understand that. " if f.intent == "unknown" else ""
            return Answer(lead + "You can ask which oven is the cheapest, the most powerful "
                          "or the biggest, how much one costs, or whether it can defrost.", [], f)
        keys = self._resolve(f)
        if not keys:
            return Answer("Which oven do you mean? Say its name, or click it.", [], f)
        if f.intent == "compare":
            if len(keys) < 2:
                if self.focus and self.focus not in keys:
                    keys = [self.focus] + keys
                else:
                    return Answer("Which two ovens should I compare?", keys, f)
            a, b = BY_KEY[keys[0]], BY_KEY[keys[1]]
            cheaper, dearer = (a, b) if a.price <= b.price else (b, a)
            bigger = a if a.volume >= b.volume else b
            return Answer(f"{_named(cheaper)} costs {dearer.price - cheaper.price} euros less "
                          f"than {_named(dearer)}, and {_named(bigger)} is bigger, with "
                          f"{bigger.volume} litres.", [cheaper.key, dearer.key, bigger.key], f)
        o = BY_KEY[keys[0]]
        if f.intent == "price":
            return Answer(f"{_named(o)} costs {o.price} euros.", [o.key], f)
        if f.intent == "power":
            return Answer(f"{_named(o)} has {o.power} watts.", [o.key], f)
        if f.intent == "size":
            return Answer(f"{_named(o)} holds {o.volume} litres.", [o.key], f)
        if f.intent in ("defrost", "grill", "convection"):
            has = getattr(o, f.intent)
            what = {"defrost": "defrost", "grill": "a grill", "convection": "convection"}[f.intent]
            if has:
                return Answer(f"Yes, {_named(o)} has {what}.", [o.key], f)
            others = [x for x in OVENS if getattr(x, f.intent)]
            alt = f" {_named(others[0])} does." if others else ""
            return Answer(f"No, {_named(o)} has no {what.removeprefix('a ')}.{alt}",
                          [o.key] + ([others[0].key] if others else []), f)
        feats = o.features
        extra = f", with {', '.join(feats[:-1]) + ' and ' + feats[-1] if len(feats) > 1 else feats[0]}" \
            if feats else ""
        return Answer(f"{_named(o)} has {o.power} watts and {o.volume} litres{extra}. "
                      f"It costs {o.price} euros.", [o.key], f)


# ---------------------------------------------------------------------------- the grammar

NAMES = [o.name.lower() for o in OVENS]


def jsgf() -> str:
    """The JSGF grammar of the questions (PocketSphinx restricts recognition to it)."""
    oven = "[the] ( " + " | ".join(NAMES) + " )"
    ref = f"( {oven} | it | this one | that one )"
    return "\n".join([
        "#JSGF V1.0;",
        "grammar microwave;",
        f"<oven> = {oven};",
        f"<ref> = {ref};",
        "<which> = which [one | oven] ( is | has ) the;",
        "<super> = cheapest | most expensive | most powerful | least powerful | biggest | "
        "smallest | most power | largest;",
        "public <q> = <which> <super>"
        " | which one costs the least"
        " | how much ( is | does ) <ref> [cost]"
        " | what does <ref> cost"
        " | how powerful is <ref>"
        " | how many watts does <ref> have"
        " | how big is <ref>"
        " | what is the volume of <ref>"
        " | ( does | can ) <ref> [have] ( defrost | a grill | convection )"
        " | can <ref> defrost"
        " | compare <oven> and <oven>"
        " | compare <ref> with <oven>"
        " | tell me about <ref>"
        " | what about <ref>"
        " | hello"
        " | what can you do;",
    ]) + "\n"


#: questions for tests and the demo's self-test: (text, intent, oven keys named)
def test_questions() -> list[tuple[str, str, list[str]]]:
    qs: list[tuple[str, str, list[str]]] = [
        ("which one is the cheapest", "cheapest", []),
        ("which oven is the most powerful", "most_powerful", []),
        ("which one is the biggest", "biggest", []),
        ("which one is the most expensive", "most_expensive", []),
        ("which one is the smallest", "smallest", []),
        ("which one costs the least", "cheapest", []),
        ("hello", "greet", []),
        ("what can you do", "help", []),
    ]
    for o in OVENS:
        n = o.name.lower()
        qs += [
            (f"how much is the {n}", "price", [o.key]),
            (f"how big is the {n}", "size", [o.key]),
            (f"how powerful is the {n}", "power", [o.key]),
            (f"does the {n} have defrost", "defrost", [o.key]),
            (f"tell me about the {n}", "describe", [o.key]),
        ]
    qs += [
        ("compare the chef and the grand", "compare", ["oven3", "oven5"]),
        ("compare the compact and the studio", "compare", ["oven1", "oven4"]),
        ("how much does it cost", "price", []),
        ("does it have a grill", "grill", []),
        ("tell me about this one", "describe", []),
    ]
    return qs
