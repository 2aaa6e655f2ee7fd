"""Video export: a session rendered offscreen, frame by frame, into an H.264 + AAC MP4.

Timing contract (also in docs/video.md)
---------------------------------------

- Frame ``k`` shows the state at exactly ``t = k / fps``: the session runs on a
  :class:`~olga.anim.clock.ManualClock` and every frame is ``session.tick(k / fps)``, the same
  ``Session`` path as the live window (only the clock differs).  The video stream's time base is
  ``1 / fps``, so frame ``k`` has ``pts = k`` and is presented at ``k / fps`` in any player.
- Audio sample ``i`` of a clip started at session time ``s`` sounds at ``s + i / sample_rate``.
  Speech said at ``t = 0`` therefore starts with the first frame.
- Length: ``D = max(end of the audio, end of the motion)`` (the motion ends when the session is
  idle, e.g. after the speech tracks have faded out); the video has
  ``frames = ceil(D * fps)`` frames (at least 1) and lasts ``frames / fps``; the audio is padded
  with silence to that same length, so both streams end together (within one AAC frame of
  1024 samples in the container, ~46 ms at 22 050 Hz; decoders trim to the exact length).
- Video: H.264 (libx264), yuv420p (so width and height must be even), CRF 18, ``+faststart``.
  Audio: AAC, mono, at the speech sample rate (eSpeak: 22 050 Hz), 96 kbit/s.

The file is written to a temporary file in the target folder and renamed at the end, so a
failed or interrupted export never leaves a half-written MP4 under the requested name.

Entry points: :func:`export_mp4` (text -> MP4, used by ``olga say -o out.mp4`` and the demo),
:func:`render_session` (any prepared session plus a :class:`Soundtrack` -> MP4, used by
``olga render SCRIPT.tcl -o out.mp4`` and the intelligibility test), :class:`Soundtrack`
(audio clips placed on the session's time line).

The package, by stage:

- ``soundtrack``  :class:`Soundtrack`, audio clips on the time line, mixed on export
- ``frames``      :class:`SessionFrames`, the one offline loop (``session.tick(k / fps)``),
  :func:`frame_count`, :func:`motion_end`, :func:`manual_session`
- ``render``      :func:`render_session`, :func:`render_still`, the frame loop
  :func:`frame_images`, :class:`VideoInfo`, size and path checks
- ``encode``      :class:`Mp4Output` (the one atomic commit/abort path), :class:`Mp4Writer`
  (PyAV: H.264 + AAC), :func:`add_audio`
- ``speech``      :func:`export_mp4`
- ``script``      :func:`render_script`, :func:`script_session`
- ``progress``    the progress bar

PyAV and the GL stack are imported only when a video is made.
"""

from __future__ import annotations

from olga.video.encode import AUDIO_BITRATE, CRF, Mp4Output, Mp4Writer, add_audio, encode_audio
from olga.video.frames import (
    DEFAULT_FPS,
    DEFAULT_LIMIT,
    SessionFrames,
    check_fps,
    frame_count,
    manual_session,
    motion_end,
)
from olga.video.progress import PROGRESS_MIN_FRAMES, Progress, want_progress
from olga.video.render import (
    DEFAULT_SIZE,
    VideoInfo,
    check_output,
    check_size,
    frame_images,
    render_session,
    render_still,
)
from olga.video.script import ScriptExit, ScriptRun, render_script, script_session
from olga.video.soundtrack import Soundtrack
from olga.video.speech import export_mp4

__all__ = [
    "AUDIO_BITRATE", "CRF", "DEFAULT_FPS", "DEFAULT_LIMIT", "DEFAULT_SIZE", "PROGRESS_MIN_FRAMES",
    "Mp4Output", "Mp4Writer", "Progress", "ScriptExit", "ScriptRun", "SessionFrames", "Soundtrack",
    "VideoInfo", "add_audio", "check_fps", "check_output", "check_size", "encode_audio",
    "export_mp4", "frame_count", "frame_images", "manual_session", "motion_end", "render_script",
    "render_session", "render_still", "script_session", "want_progress",
]
