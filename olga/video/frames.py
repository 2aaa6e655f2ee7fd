"""The one loop that drives a session offline: frame ``k`` is ``session.tick(k / fps)``.

:class:`SessionFrames` is what the video exporter renders from and what the animation exporters
(``olga.export``) sample, so frame ``k`` of a video and of an animation file are the same state.
See the timing contract in ``olga.video`` (and docs/video.md).  Seconds and frames per second.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

from olga.errors import OlgaError
from olga.video.studio import current as current_studio

DEFAULT_FPS = 30.0
#: seconds of animation after which a session that never goes idle is cut
DEFAULT_LIMIT = 600.0


def frame_count(duration: float, fps: float) -> int:
    """``ceil(duration * fps)`` frames (at least 1): frame ``k`` is at ``k / fps``, so the last
    frame is at or after ``duration - 1 / fps`` and the video covers the whole duration."""
    return max(1, int(math.ceil(duration * fps - 1e-9)))


def check_fps(fps: float) -> float:
    fps = float(fps)
    if not (math.isfinite(fps) and 1.0 <= fps <= 240.0):
        raise OlgaError(f"fps {fps!r}: must be within 1..240 frames per second")
    return fps


def motion_end(session, start: float = 0.0, limit: float = DEFAULT_LIMIT) -> float:
    """When the session goes idle (no moving channel, no callback due), seconds; ``start``
    if it is idle already.  Callbacks may start new motion, so this is only a first estimate;
    :func:`render_session` keeps rendering while the session is busy."""
    end = start
    if session.mixer is not None:
        nxt = session.mixer.next_change(start)
        if nxt is not None:
            end = max(end, nxt)
    pending = session.pending()
    if pending:
        end = max(end, pending[-1][0])
    return min(end, start + limit)


class SessionFrames:
    """The one loop that drives a session offline: frame ``k`` is ``session.tick(k / fps)``.

    ``session`` must be on a :class:`~olga.anim.clock.ManualClock` at 0 (as made by
    :func:`manual_session`); its clock is set to ``fps``.  Iterating yields ``(k, t, vertices)``
    with ``t = clock.frame(k) = k / fps`` exactly and ``vertices (n, 3) float32`` what the tick
    returned; ``before_frame(session, k)`` runs before each tick (e.g. to pump a Tcl event loop).

    How many frames: ``frame_count(duration, fps)`` for a given ``duration``; by default until
    ``soundtrack`` has ended and the session is idle (see the module docstring).  ``planned`` is
    the current estimate (it grows when a callback starts new motion or sound), ``count`` the
    frames yielded so far.  A session still busy after ``limit`` seconds is cut there, with a
    message on stderr naming ``label``.  Used by :func:`render_session` (video) and
    ``olga.export`` (animation files), so both see the same frames.
    """

    def __init__(self, session, fps: float = DEFAULT_FPS, *, soundtrack=None,
                 duration: float | None = None, limit: float = DEFAULT_LIMIT, before_frame=None,
                 label: str = "video"):
        from olga.anim.clock import ManualClock

        self.fps = check_fps(fps)
        self.session = session
        self.soundtrack = soundtrack
        self.limit = float(limit)
        self.before_frame = before_frame
        self.label = label
        session.require_character()
        clock = session.clock
        if not isinstance(clock, ManualClock):
            raise OlgaError("render_session needs a session on a ManualClock (frame k at k / fps)")
        clock.fps = self.fps
        t0 = clock.now()
        if t0 != 0.0:
            raise OlgaError(f"render_session starts at t = 0, but the session clock is at {t0:g} s")
        self.clock = clock
        self.fixed = duration is not None
        if duration is not None:
            duration = float(duration)
            if not (math.isfinite(duration) and duration > 0):
                raise OlgaError(f"video duration must be a positive number of seconds, got "
                                f"{duration!r}")
        else:
            audio_end = soundtrack.end if soundtrack is not None else 0.0
            duration = max(audio_end, motion_end(session, 0.0, self.limit))
        self.planned = frame_count(duration, self.fps)
        self.count = 0

    def __iter__(self):
        session, fps = self.session, self.fps
        k = 0
        while True:
            if self.before_frame is not None:
                self.before_frame(session, k)
            t = self.clock.frame(k)
            yield k, t, session.tick(t)
            k += 1
            self.count = k
            if k >= self.planned:
                if self.fixed:
                    return
                if k / fps >= self.limit:
                    sys.stderr.write(f"{self.label}: still busy after {self.limit:g} s of "
                                     "animation; the video stops there\n")
                    return
                # a callback started new motion or sound: keep going until both have ended
                sound_end = self.soundtrack.end if self.soundtrack is not None else 0.0
                if session.busy(k / fps) or k < frame_count(sound_end, fps):
                    self.planned = max(k + 1, frame_count(sound_end, fps))
                    continue
                return


def manual_session(character=None, fps: float = DEFAULT_FPS):
    """A :class:`~olga.session.Session` on a :class:`ManualClock` at 0, with ``character``
    (a Character, a file name, or None for ``olga.paths.default_character()``) on stage."""
    from olga import paths
    from olga.anim.clock import ManualClock
    from olga.session import Session

    session = Session(clock=ManualClock(fps=check_fps(fps)))
    if character is None or isinstance(character, (str, os.PathLike)):
        file = Path(character).expanduser() if character is not None else paths.default_character()
        if not file.exists():
            raise OlgaError(f"{file}: no such character file")
        studio = current_studio()
        if studio is not None:  # a batch worker: each file loaded once (olga.video.studio)
            session.set_character(studio.character(file), file)
        else:
            session.load(file)
    else:
        session.set_character(character)
    return session
