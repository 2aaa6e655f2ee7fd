"""Each BML behaviour as Olga realises it: its sync points (seconds after its start) and the
Tcl template call that plays it (``tcl/lib``: ``point``, ``beat``, ``wave``, ``shrug``,
``nod``, ``shake``, ``lookat``, ``olga::stroke``).

The timings follow the templates' own arithmetic (the effort model of ``olga::effort``: speed
``0.6 + 0.9 e``); tests/test_bml.py measures the strokes on the session clock, so a template
that changes its timing without this table is caught.  Behaviours with a hold (pointing,
gaze, faceLexeme, shrug, posture) can be stretched: two constraints on one behaviour (say
``start`` and ``end``) set its hold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from olga.bml.parse import SYNC_POINTS, Behaviour, BMLError
from olga.tclbridge import quote


def speed(effort: float) -> float:
    return 0.6 + 0.9 * min(1.0, max(0.0, effort))


@dataclass
class Plan:
    """A behaviour ready to go: ``offsets`` of its sync points from its start; ``script``
    (Tcl, evaluated at its start) or ``speech`` (pre-synthesised parts); ``hold``: the
    stretchable part (None: fixed), ``replan(hold)`` gives the plan with another hold."""

    behaviour: Behaviour
    offsets: dict[str, float]
    script: str = ""
    hold: float | None = None
    replan: object = None
    speech: dict | None = None
    gesture: bool = False  # gesture events (start, stroke, end)
    warnings: list[str] = field(default_factory=list)

    @property
    def duration(self) -> float:
        return self.offsets["end"]


def _num(b: Behaviour, attr: str, default: float, lo: float, hi: float) -> float:
    text = b.attrs.get(attr)
    if text is None:
        return default
    try:
        v = float(text)
    except ValueError:
        raise BMLError(f'{b.where(attr)}: "{text}" is not a number') from None
    if not math.isfinite(v) or not lo <= v <= hi:
        raise BMLError(f"{b.where(attr)}: {text} is not within {lo:g}..{hi:g}")
    return v


def _choice(b: Behaviour, attr: str, choices, default: str | None = None) -> str:
    text = b.attrs.get(attr)
    if text is None:
        if default is None:
            raise BMLError(f"{b.where(attr)}: missing (one of {', '.join(choices)})")
        return default
    word = text.strip().upper()
    if word not in choices:
        raise BMLError(f'{b.where(attr)}: "{text}" must be one of {", ".join(choices)}')
    return word


def _offsets(**points) -> dict[str, float]:
    out = {}
    last = 0.0
    for sp in SYNC_POINTS:
        v = max(last, float(points.get(sp, last)))
        out[sp] = v
        last = v
    return out


# ---------------------------------------------------------------------------- gestures

GESTURES = ("POINT", "BEAT", "WAVE", "SHRUG")
HANDS = {"LEFT_HAND": "left", "RIGHT_HAND": "right", "BOTH_HANDS": "auto"}


def _point(b: Behaviour, target: str, hold: float | None = None) -> Plan:
    effort = _num(b, "effort", 0.5, 0.0, 1.0)
    d = _num(b, "duration", 0.6, 0.1, 5.0)
    hold = _num(b, "hold", 1.0, 0.0, 60.0) if hold is None else hold
    mode = _choice(b, "mode", tuple(HANDS), "RIGHT_HAND") if "mode" in b.attrs else None
    arm = HANDS[mode] if mode else "auto"
    rise = max(0.1, d / speed(effort))
    stroke = 0.8 * rise  # the overshoot's peak (olga::stroke: at 0.8 of the rise)
    settle = 1.3 * rise
    offsets = _offsets(start=0, ready=0.5 * rise, strokeStart=0.5 * rise, stroke=stroke,
                       strokeEnd=settle + hold, relax=settle + hold,
                       end=settle + hold + 1.2 * d)
    script = (f"point {quote(target)} -arm {arm} -duration {d!r} -effort {effort!r} "
              f"-hold {hold!r}")
    return Plan(b, offsets, script, hold, lambda h: _point(b, target, h), gesture=True)


def _beat(b: Behaviour) -> Plan:
    effort = _num(b, "effort", 0.7, 0.0, 1.0)
    d = _num(b, "duration", 0.35, 0.1, 3.0)
    mode = _choice(b, "mode", tuple(HANDS), "RIGHT_HAND") if "mode" in b.attrs else None
    arm = {"left": "left", "right": "right", "auto": "both"}[HANDS[mode]] if mode else "right"
    ts = d / 0.35 / speed(effort)
    # stroke: the forearm's flick (its pulse peaks at 0.12; the head's comes at 0.1)
    offsets = _offsets(start=0, ready=0.05 * ts, strokeStart=0.05 * ts, stroke=0.12 * ts,
                       strokeEnd=0.22 * ts, relax=0.22 * ts, end=0.4 * ts)
    return Plan(b, offsets, f"beat -effort {effort!r} -arm {arm} -duration {d!r}",
                gesture=True)


def _wave(b: Behaviour) -> Plan:
    effort = _num(b, "effort", 0.5, 0.0, 1.0)
    d = _num(b, "duration", 0.5, 0.1, 5.0)
    times = int(_num(b, "repetition", 3, 1, 10))
    mode = _choice(b, "mode", ("LEFT_HAND", "RIGHT_HAND"), "RIGHT_HAND")
    sp = speed(effort)
    rise = d / sp
    period = 0.32 / math.sqrt(sp)
    swing_end = rise + times * period
    offsets = _offsets(start=0, ready=rise, strokeStart=rise, stroke=rise + 0.5 * period,
                       strokeEnd=swing_end, relax=swing_end + 0.15,
                       end=swing_end + 1.2 * d)
    arm = HANDS[mode]
    return Plan(b, offsets, f"wave -arm {arm} -times {times} -duration {d!r} "
                            f"-effort {effort!r}", gesture=True)


def _shrug(b: Behaviour, hold: float | None = None) -> Plan:
    effort = _num(b, "effort", 0.5, 0.0, 1.0)
    amount = _num(b, "amount", 1.0, 0.0, 2.0)
    rise = 0.3 / speed(effort)
    hold = max(0.0, _num(b, "duration", 1.2, 0.2, 30.0) - 2 * rise - 0.3) if hold is None \
        else hold
    duration = hold + 2 * rise + 0.3
    offsets = _offsets(start=0, ready=0.8 * rise, strokeStart=0.8 * rise, stroke=0.8 * rise,
                       strokeEnd=rise + hold, relax=rise + hold, end=duration)
    return Plan(b, offsets, f"shrug -duration {duration!r} -intensity {amount!r} "
                            f"-effort {effort!r}", hold, lambda h: _shrug(b, h), gesture=True)


def gesture(b: Behaviour, target_ok) -> Plan:
    lexeme = _choice(b, "lexeme", GESTURES)
    if lexeme == "POINT":
        return _point(b, _target(b, target_ok))
    return {"BEAT": _beat, "WAVE": _wave, "SHRUG": _shrug}[lexeme](b)


def pointing(b: Behaviour, target_ok) -> Plan:
    return _point(b, _target(b, target_ok))


def _target(b: Behaviour, target_ok) -> str:
    target = b.attrs.get("target")
    if not target:
        raise BMLError(f"{b.where('target')}: missing (a named target, olga::target)")
    problem = target_ok(target)
    if problem:
        raise BMLError(f'{b.where("target")}: "{target}": {problem}')
    return target


# ---------------------------------------------------------------------------- head

HEAD = ("NOD", "SHAKE")


def head(b: Behaviour) -> Plan:
    lexeme = _choice(b, "lexeme", HEAD)
    times = int(_num(b, "repetition", 1, 1, 10))
    amount = _num(b, "amount", 0.5, 0.0, 1.0)
    p = (0.45 if lexeme == "NOD" else 0.5) / speed(0.5)
    if lexeme == "NOD":
        amp = 20.0 * amount
        offsets = _offsets(start=0, ready=0.2 * p, strokeStart=0.2 * p, stroke=0.45 * p,
                           strokeEnd=(times - 0.1) * p, relax=(times - 0.1) * p,
                           end=times * p + 0.15)
        script = f"nod -times {times} -amplitude {amp!r}"
    else:
        amp = 24.0 * amount
        offsets = _offsets(start=0, ready=0.1 * p, strokeStart=0.1 * p, stroke=0.25 * p,
                           strokeEnd=(times - 0.25) * p, relax=(times - 0.25) * p,
                           end=times * p + 0.2)
        script = f"shake -times {times} -amplitude {amp!r}"
    return Plan(b, offsets, script, gesture=True)


# ---------------------------------------------------------------------------- gaze

INFLUENCE = {"EYES": 0.0, "HEAD": 0.6, "SHOULDER": 0.8, "WAIST": 0.9, "WHOLE": 0.9}


def gaze(b: Behaviour, target_ok, hold: float | None = None) -> Plan:
    target = _target(b, target_ok)
    influence = _choice(b, "influence", tuple(INFLUENCE), "HEAD")
    d = _num(b, "duration", 0.5, 0.1, 5.0) / speed(0.5)
    warnings = []
    if influence in ("SHOULDER", "WAIST", "WHOLE"):
        warnings.append(f"{b.where('influence')}: {influence}: Olga has no torso joints; "
                        "the head turns most of the way")
    for attr in ("offsetAngle", "offsetDirection"):
        if attr in b.attrs:
            warnings.append(f"{b.where(attr)}: not realised (she looks at the target itself)")
    constrained_end = any(sp in b.constraints for sp in ("relax", "end"))
    if hold is None:
        hold = _num(b, "hold", 1.0, 0.0, 600.0) if constrained_end or "hold" in b.attrs \
            else None
    if hold is None:  # keeps looking
        offsets = _offsets(start=0, ready=d, strokeStart=d, stroke=d, strokeEnd=d, relax=d,
                           end=d)
        script = f"lookat {quote(target)} -duration {d!r} -head {INFLUENCE[influence]!r}"
        return Plan(b, offsets, script, 0.0, lambda h: gaze(b, target_ok, h),
                    warnings=warnings)
    offsets = _offsets(start=0, ready=d, strokeStart=d, stroke=d, strokeEnd=d + hold,
                       relax=d + hold, end=2 * d + hold)
    script = (f"lookat {quote(target)} -duration {d!r} -head {INFLUENCE[influence]!r} "
              f"-hold {hold!r}")
    return Plan(b, offsets, script, hold, lambda h: gaze(b, target_ok, h), warnings=warnings)


# ---------------------------------------------------------------------------- face

#: BML faceLexeme -> additive offsets at amount 1 (Olga's parameters; docs/bml.md)
FACE = {
    "RAISE_BROWS": {"eyebrow_raise": 90},
    "LOWER_BROWS": {"eyebrow_raise": -45, "eyebrow_shape": -60},
    "OBLIQUE_BROWS": {"eyebrow_shape": 90},
    "RAISE_MOUTH_CORNERS": {"smile": 90, "mouth_width": 30},
    "LOWER_MOUTH_CORNERS": {"smile": -40, "lip_protrusion": 20},
    "OPEN_MOUTH": {"jaw_rotation": 14},
    "OPEN_LIPS": {"jaw_rotation": 4},
    "CLOSE_EYES": {"eyelid_closure": 95},
    "WIDEN_EYES": {"eyebrow_raise": 50, "eyelid_closure": -20},
}
#: lexemes of one side only: realised on both sides (Olga's brows and mouth corners are one
#: parameter each), with a warning
ONE_SIDED = {"RAISE_LEFT_BROW": "RAISE_BROWS", "RAISE_RIGHT_BROW": "RAISE_BROWS",
             "LOWER_LEFT_BROW": "LOWER_BROWS", "LOWER_RIGHT_BROW": "LOWER_BROWS",
             "RAISE_LEFT_MOUTH_CORNER": "RAISE_MOUTH_CORNERS",
             "RAISE_RIGHT_MOUTH_CORNER": "RAISE_MOUTH_CORNERS",
             "LOWER_LEFT_MOUTH_CORNER": "LOWER_MOUTH_CORNERS",
             "LOWER_RIGHT_MOUTH_CORNER": "LOWER_MOUTH_CORNERS"}


def face(b: Behaviour, has_param, hold: float | None = None) -> Plan:
    lexeme = _choice(b, "lexeme", tuple(FACE) + tuple(ONE_SIDED))
    warnings = []
    if lexeme in ONE_SIDED:
        warnings.append(f"{b.where('lexeme')}: {lexeme}: Olga moves both sides together")
        lexeme = ONE_SIDED[lexeme]
    amount = _num(b, "amount", 0.5, 0.0, 1.0)
    attack = _num(b, "attack", 0.3, 0.02, 5.0)
    if hold is None:
        hold = _num(b, "hold", 1.0, 0.0, 600.0)
    offsets = _offsets(start=0, ready=attack, strokeStart=attack, stroke=attack,
                       strokeEnd=attack + hold, relax=attack + hold, end=2 * attack + hold)
    lines = []
    missing = []
    for name, value in FACE[lexeme].items():
        if not has_param(name):
            missing.append(name)
            continue
        lines.append(f"olga::stroke {name} {value * amount * 2.0!r} -mode add -layer expression "
                     f"-rise {attack!r} -hold {hold!r} -back {attack!r}")
    if missing:
        warnings.append(f"{b.where('lexeme')}: {lexeme}: the character has no "
                        f"{', '.join(missing)}")
    return Plan(b, offsets, "; ".join(lines), hold, lambda h: face(b, has_param, h),
                warnings=warnings)


# ---------------------------------------------------------------------------- posture

POSES = {
    ("HEAD", "TILT_LEFT"): {"neck_roll": 10},
    ("HEAD", "TILT_RIGHT"): {"neck_roll": -10},
    ("HEAD", "DOWN"): {"neck_pitch": -10},
    ("HEAD", "UP"): {"neck_pitch": 8},
}


def posture(b: Behaviour, has_param, hold: float | None = None) -> Plan:
    warnings = []
    values: dict[str, float] = {}
    for part, lex in b.parts:
        if part == "STANCE":
            if lex not in ("STANDING", ""):
                warnings.append(f"{b.where()}: stance {lex}: Olga stands (no legs to move)")
            continue
        pose = POSES.get((part, lex))
        if pose is None:
            known = ", ".join(f"{p}/{lx}" for p, lx in POSES)
            warnings.append(f"{b.where()}: <pose part=\"{part}\" lexeme=\"{lex}\">: not "
                            f"realised (Olga has the joints for {known})")
            continue
        values.update(pose)
    rise = 0.6
    ends = any(sp in b.constraints for sp in ("relax", "end"))
    if hold is None:
        hold = _num(b, "hold", 2.0, 0.0, 600.0) if ends or "hold" in b.attrs else None
    back = -1 if hold is None else rise
    h = 0.0 if hold is None else hold
    end = rise if hold is None else 2 * rise + hold
    offsets = _offsets(start=0, ready=rise, strokeStart=rise, stroke=rise,
                       strokeEnd=rise + h, relax=rise + h, end=end)
    lines = [f"olga::stroke {n} {v!r} -mode add -layer gesture -rise {rise} -hold {h!r} "
             f"-back {back}" for n, v in values.items() if has_param(n)]
    return Plan(b, offsets, "; ".join(lines), h, lambda x: posture(b, has_param, x),
                warnings=warnings)
