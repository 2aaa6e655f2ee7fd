"""The BML realizer: a block's constraints solved into one schedule, then played by the
templates, the speech and the mixer.

:meth:`Realizer.submit` does everything that can fail first: parse and check the block
(:mod:`olga.bml.parse`), plan each behaviour (:mod:`olga.bml.lexemes`: lexemes, amounts,
targets), synthesise its speech (the sync times are the ``<mark>`` times of that very
synthesis, which is what is then played), solve the constraints; only then is anything put
on the session's clock.  A block that fails is refused whole, with an error naming the element
and the attribute.

Solving.  Every behaviour has its sync points at fixed offsets from its start (a hold may
stretch, see lexemes).  A behaviour without constraints starts with the block; one constraint
(``stroke="s1:tm1"``) fixes its start; a second on the same behaviour stretches its hold, or
is reported as a warning if it cannot be met.  ``<constraint><synchronize>`` makes its sync
points equal (the first, or ``ref``, leads); ``<before>``/``<after>`` are checked.  References
must not form a cycle.  If something would start before the block (a stroke early in the
speech needs its preparation first), the whole block, speech included, is moved later.

Composition: ``MERGE`` (default) starts now beside whatever plays; ``APPEND`` after every block
still scheduled has ended; ``REPLACE`` stops them (and everything that moves) first.

Feedback, through ``emit(kind, event)``: ``bml`` events ``blockProgress`` (start, end),
``syncPointProgress`` (every sync point of every behaviour, when it is reached), ``warning``;
``gesture`` events ``gesture_start|gesture_stroke|gesture_end`` for gestures, pointing and
head movements.  Times on the session clock.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

from olga.bml import lexemes
from olga.bml.parse import SYNC_POINTS, Block, BMLError, Ref, parse
from olga.errors import OlgaError

_serial = itertools.count(1)


@dataclass
class Scheduled:
    block: Block
    owner: int | None
    start: float  # session time
    end: float
    sync: dict[str, float]  # "beh:sync" -> session time
    at_ids: list[int] = field(default_factory=list)
    done: bool = False


class Realizer:
    """Realises BML blocks on the session of ``interp`` (the main interpreter).

    ``client_interp(owner)``: the interpreter a block of that owner is played in (a client's
    safe interpreter, so its own gesture procedures apply); None: the main one.
    ``emit(kind, event)``: feedback (see the module docstring)."""

    def __init__(self, interp, emit=None, client_interp=None):
        self.interp = interp
        self.session = interp.context.session
        self.emit = emit or (lambda kind, event, only=None: None)
        self.client_interp = client_interp or (lambda owner: None)
        self.blocks: dict[str, Scheduled] = {}

    # ------------------------------------------------------------------ the public side

    def submit(self, owner, text: str) -> dict:
        """Check, schedule and start a block; returns its schedule (session times):
        ``{block, start, end, sync: {"beh:sync": t}, warnings}``."""
        block = parse(text)
        self._tidy()
        if block.id in self.blocks:
            raise BMLError(f'<bml id="{block.id}">, attribute id: a block of that id is '
                           "still scheduled")
        target = self.client_interp(owner) or self.interp
        plans = {b.id: self._plan(b, target) for b in block.behaviours}
        starts, warnings = solve(block, plans)
        warnings = block.warnings + [w for p in plans.values() for w in p.warnings] + warnings
        now = self.session.now()
        if block.composition == "APPEND":
            t0 = max([now] + [s.end for s in self.blocks.values() if not s.done])
        else:
            t0 = now
        if block.composition == "REPLACE":
            self._replace()
        elif any(p.speech for p in plans.values()) and self._speaking() and \
                block.composition == "MERGE":
            warnings.append(f'<bml id="{block.id}">: speech of an earlier block (or of '
                            'olga::say) is playing: this speech waits for it and its sync '
                            'points come late (use composition="APPEND")')
        sync = {}
        end = 0.0
        for bid, plan in plans.items():
            for sp, off in plan.offsets.items():
                sync[f"{bid}:{sp}"] = t0 + starts[bid] + off
            for sid, off in (plan.speech or {}).get("syncs", {}).items():
                sync[f"{bid}:{sid}"] = t0 + starts[bid] + off
            end = max(end, starts[bid] + plan.duration)
        sch = Scheduled(block, owner, t0, t0 + end, sync)
        self.blocks[block.id] = sch
        self._schedule(sch, plans, starts, target, warnings)
        return {"block": block.id, "start": round(t0, 4), "end": round(t0 + end, 4),
                "sync": {k: round(v, 4) for k, v in sync.items()}, "warnings": warnings}

    def forget(self, owner) -> None:
        """Cancel what is still to come of ``owner``'s blocks (a client that left)."""
        for sch in list(self.blocks.values()):
            if sch.owner == owner and not sch.done:
                self._cancel(sch, "cancelled")

    # ------------------------------------------------------------------ planning

    def _plan(self, b, target) -> lexemes.Plan:
        session = self.session

        def target_ok(name: str) -> str | None:
            r = target.evaluate(f"olga::locate {_q(name)}")
            return None if r.code != 1 else r.result

        def has_param(name: str) -> bool:
            return session.character is not None and session.character.has_param(name)

        if b.kind == "speech":
            return self._speech_plan(b)
        if b.kind == "gesture":
            return lexemes.gesture(b, target_ok)
        if b.kind == "pointing":
            return lexemes.pointing(b, target_ok)
        if b.kind == "head":
            return lexemes.head(b)
        if b.kind == "gaze":
            return lexemes.gaze(b, target_ok)
        if b.kind == "faceLexeme":
            return lexemes.face(b, has_param)
        if b.kind == "posture":
            return lexemes.posture(b, has_param)
        raise BMLError(f"{b.where()}: not a behaviour Olga realises")  # parse() prevents it

    def _speech_plan(self, b) -> lexemes.Plan:
        from olga.anim.clock import ManualClock
        from olga.speech import tts

        voice = b.attrs.get("voice", "en")
        session = self.session
        try:
            tts.check(voice, 175, 50)
            live = session.soundtrack is None and not isinstance(session.clock, ManualClock)
            ssml = f"<speak>{b.text}</speak>"
            parts = list(tts.stream(ssml, voice=voice, ssml=True,
                                    unit="clause" if live else "sentence"))
        except OlgaError as exc:
            raise BMLError(f"{b.where()}: {exc}") from None
        syncs, offset = {}, 0.0
        for part in parts:
            for m in part.marks:
                syncs[m.name.rsplit(":", 1)[-1]] = offset + m.time
            offset += part.duration
        missing = [s for s in b.syncs if s not in syncs]
        if missing:
            raise BMLError(f'{b.where()}: <sync id="{missing[0]}"> got no time from the '
                           "synthesis")
        offsets = lexemes._offsets(start=0, ready=0, strokeStart=0, stroke=0, strokeEnd=offset,
                                   relax=offset, end=offset)
        plain = " ".join(str(getattr(p, "text", "")) for p in parts[:1])
        return lexemes.Plan(b, offsets, speech={"parts": parts, "syncs": syncs,
                                                "voice": voice, "text": ssml, "plain": plain})

    # ------------------------------------------------------------------ scheduling

    def _at(self, sch: Scheduled, t: float, fn) -> None:
        delay = max(0.0, t - self.session.now())
        sch.at_ids.append(self.session.at(delay, fn))

    def _schedule(self, sch: Scheduled, plans, starts, target, warnings) -> None:
        block = sch.block
        for w in warnings:
            self.emit("bml", {"event": "warning", "block": block.id, "message": w})
        self._at(sch, sch.start, lambda: self._progress(sch, "start"))
        for bid, plan in sorted(plans.items(), key=lambda kv: starts[kv[0]]):
            t = sch.start + starts[bid]
            self._at(sch, t, lambda p=plan: self._play(sch, p, target))
            for sp in SYNC_POINTS:
                self._at(sch, sch.sync[f"{bid}:{sp}"],
                         lambda s=sp, b=bid: self._sync(sch, b, s, plans[b]))
            for sid in (plan.speech or {}).get("syncs", {}):
                self._at(sch, sch.sync[f"{bid}:{sid}"],
                         lambda s=sid, b=bid: self._sync(sch, b, s, plans[b]))
        self._at(sch, sch.end, lambda: self._finish(sch))

    def _play(self, sch: Scheduled, plan: lexemes.Plan, target) -> None:
        if plan.speech is not None:
            from olga.speech.speaker import Request, Speaker

            Speaker.of(self.session).say(Request(PartsSource(plan.speech["text"],
                                                             plan.speech["parts"])))
            return
        if not plan.script:
            return
        r = target.evaluate(plan.script)
        if r.code == 1:
            self.emit("bml", {"event": "warning", "block": sch.block.id,
                              "message": f"{plan.behaviour.where()}: {r.result}"})

    def _sync(self, sch: Scheduled, bid: str, sync: str, plan) -> None:
        self.emit("bml", {"event": "syncPointProgress", "block": sch.block.id, "id": bid,
                          "sync": sync, "ref": f"{sch.block.id}:{bid}:{sync}"})
        if plan.gesture and sync in ("start", "stroke", "end"):
            lex = plan.behaviour.attrs.get("lexeme", plan.behaviour.kind).upper()
            self.emit("gesture", {"event": f"gesture_{sync}", "block": sch.block.id,
                                  "id": bid, "lexeme": lex})

    def _progress(self, sch: Scheduled, status: str) -> None:
        self.emit("bml", {"event": "blockProgress", "block": sch.block.id, "status": status,
                          "ref": f"{sch.block.id}:{status}"})

    def _finish(self, sch: Scheduled) -> None:
        sch.done = True
        self._progress(sch, "end")
        self._tidy()

    def _cancel(self, sch: Scheduled, status: str) -> None:
        for ident in sch.at_ids:
            self.session.cancel_at(ident)
        sch.done = True
        self._progress(sch, status)

    def _replace(self) -> None:
        for sch in list(self.blocks.values()):
            if not sch.done:
                self._cancel(sch, "cancelled")
        self.interp.evaluate("olga::stop")
        self._tidy()

    def _speaking(self) -> bool:
        sp = self.session.speaker
        return bool(sp is not None and sp.saying)

    def _tidy(self) -> None:
        for bid in [k for k, s in self.blocks.items() if s.done]:
            del self.blocks[bid]


class PartsSource:
    """A speech source (``olga.speech.speaker``) of parts synthesised before: the schedule's
    sync times are their mark times (a second synthesis would drift by some ms)."""

    def __init__(self, text: str, parts: list):
        self.text = text
        self._parts = list(parts)

    def check(self) -> None:
        if not self._parts:
            raise OlgaError("nothing to say: no parts")

    def parts(self, live: bool):
        yield from self._parts


def _q(s: str) -> str:
    from olga.tclbridge import quote

    return quote(s)


# ---------------------------------------------------------------------------- solving


def solve(block: Block, plans: dict) -> tuple[dict[str, float], list[str]]:
    """Start times (seconds after the block's start, all >= 0) of the block's behaviours;
    ``plans`` may be replaced by stretched ones.  Also the warnings."""
    warnings: list[str] = []
    cons: dict[str, dict[str, Ref]] = {b.id: dict(b.constraints) for b in block.behaviours}
    for c in block.constraints:
        if c.kind != "synchronize":
            continue
        refs = ([c.ref] if c.ref is not None else []) + c.refs
        lead = refs[0]
        for r in refs[1:]:
            point = _check_ref(block, plans, r, c.where)
            if point is None:
                raise BMLError(f"{c.where}: <sync ref=\"{r}\">: a time cannot be moved; "
                               "put it first (it leads)")
            bid, sync = point
            if sync in cons[bid]:
                warnings.append(f"{c.where}: {r} is constrained twice; the behaviour's own "
                                "attribute wins")
                continue
            cons[bid][sync] = Ref(lead.behaviour, lead.sync, lead.offset - r.offset, lead.block)
    starts: dict[str, float] = {}
    visiting: list[str] = []

    def time_of(ref: Ref, where: str) -> float:
        point = _check_ref(block, plans, ref, where)
        if point is None:  # seconds after the block's start
            return ref.offset
        bid, sync = point
        resolve(bid)
        return starts[bid] + _offset(plans[bid], sync) + ref.offset

    def resolve(bid: str) -> None:
        if bid in starts:
            return
        if bid in visiting:
            cycle = " -> ".join(visiting[visiting.index(bid):] + [bid])
            raise BMLError(f"block {block.id}: the constraints form a cycle ({cycle})")
        visiting.append(bid)
        b = block.get(bid)
        if b is None:  # plans and constraints are made from the block's own behaviours
            raise BMLError(f"block {block.id}: no behaviour {bid!r}")
        own = sorted(cons[bid].items(), key=lambda kv: _order(plans[bid], kv[0]))
        if not own:
            starts[bid] = 0.0
        else:
            sync, ref = own[0]
            _check_sync(plans[bid], sync, b.where(sync))
            t = time_of(ref, b.where(sync))
            starts[bid] = t - _offset(plans[bid], sync)
            for sync2, ref2 in own[1:]:
                _check_sync(plans[bid], sync2, b.where(sync2))
                t2 = time_of(ref2, b.where(sync2))
                have = starts[bid] + _offset(plans[bid], sync2)
                delta = t2 - have
                if abs(delta) < 1e-4:
                    continue
                plan = plans[bid]
                if plan.replan is not None and plan.hold is not None and \
                        _order(plan, sync2) >= SYNC_POINTS.index("strokeEnd") and \
                        plan.hold + delta >= 0:
                    plans[bid] = plan.replan(plan.hold + delta)
                else:
                    warnings.append(f"{b.where(sync2)}: cannot also be at {ref2} (off by "
                                    f"{delta:+.3f} s): kept {sync} at {ref}")
        visiting.pop()

    for b in block.behaviours:
        resolve(b.id)
    shift = -min(starts.values(), default=0.0)
    if shift > 0:
        for bid in starts:
            starts[bid] += shift
    for c in block.constraints:
        if c.kind == "synchronize":
            continue
        if c.ref is None:  # the parser refuses it
            raise BMLError(f"{c.where}: attribute ref is missing")
        pivot = time_of(c.ref, c.where) - (shift if c.ref.behaviour is None else 0)
        for r in c.refs:
            t = time_of(r, c.where)
            ok = t <= pivot + 1e-4 if c.kind == "before" else t >= pivot - 1e-4
            if not ok:
                warnings.append(f"{c.where}: {r} is not {c.kind} {c.ref} "
                                f"({t - pivot:+.3f} s)")
    if any(not math.isfinite(v) for v in starts.values()):
        raise BMLError(f"block {block.id}: the constraints give no finite times")
    return starts, warnings


def _order(plan, sync: str) -> int:
    if sync in SYNC_POINTS:
        return SYNC_POINTS.index(sync)
    return 3  # a speech's own sync: treat like its middle


def _offset(plan, sync: str) -> float:
    if sync in plan.offsets:
        return plan.offsets[sync]
    return plan.speech["syncs"][sync]


def _check_sync(plan, sync: str, where: str) -> None:
    names = list(plan.offsets) + list((plan.speech or {}).get("syncs", {}))
    if sync not in names:
        raise BMLError(f'{where}: "{sync}" is not a sync point of '
                       f'<{plan.behaviour.kind} id="{plan.behaviour.id}"> '
                       f"(it has {', '.join(names)})")


def _check_ref(block: Block, plans: dict, ref: Ref, where: str) -> tuple[str, str] | None:
    """``(behaviour id, sync point)`` of a reference to a behaviour of ``block``, checked
    (BMLError); None for a time in seconds."""
    if ref.behaviour is None:
        return None
    if ref.block is not None and ref.block != block.id:
        raise BMLError(f'{where}: "{ref}" refers to block {ref.block}: references to other '
                       'blocks are not supported (use composition="APPEND")')
    if ref.behaviour not in plans:
        known = ", ".join(plans) or "none"
        raise BMLError(f'{where}: "{ref}": no behaviour "{ref.behaviour}" in block '
                       f"{block.id} (it has {known})")
    if ref.sync is None:  # the parser gives one with every behaviour
        raise BMLError(f'{where}: "{ref}" names no sync point')
    _check_sync(plans[ref.behaviour], ref.sync, where)
    return ref.behaviour, ref.sync
