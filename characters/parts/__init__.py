"""Shared construction code for the characters built from code (Olga and the human face).

Geometry helpers return ``(vertices (k, 3) float64, faces (f, 3) int64)`` in millimetres; the
rigging helpers add parts, landmarks and the standard parameters (docs/parameters.md) to an
:class:`olga.build.CharacterBuilder`.

Conventions: millimetres, +Y up, the character looks towards +Z, +X is its left; degrees.
Everything is deterministic (no random numbers), so a build script reproduces its file exactly.

One module per body part, and the primitives they share:

=============  ==========================================================================
module         what
=============  ==========================================================================
geometry       mesh primitives (ellipsoids, caps, tubes, capsules, sweeps ...) and helpers
face           :class:`FaceSpec` (a face's proportions), colours, the head surface ``Face``
lips           the lip line, a lip, a row of teeth
mouth          the mouth's parts (teeth, tongue, cavity, lips, skin, palate, nose)
mouth_rig      the mouth's weights and its speech and face parameters
eyes           eyes, lids, lashes, brows, and their parameters (eyelids, brows, gaze)
head           :func:`build_face`: the stages above in order, and the face's landmarks
body           the neck joint, the arms (:class:`ArmSpec`, :func:`build_arm`) and their joints
scripts        the builder and command line every build script shares
=============  ==========================================================================

The build scripts (``build_olga.py``, ``build_human.py``, ``build_testhead.py``) import this
package as ``parts`` (the folder is on their ``sys.path``) and use the names below.
"""

from __future__ import annotations

from olga.maths import falloff, smoothstep

from .body import ARM_STAGES, ArmSpec, arm_parameters, build_arm, neck_parameters
from .face import DEFAULT_COLORS, Face, FaceSpec
from .geometry import (
    capsule,
    cylinder,
    ellipsoid,
    fan,
    grid_faces,
    hair_shell,
    merge,
    orient_closed,
    revolve,
    rot,
    shell,
    sphere_cap,
    sweep,
    tube,
)
from .head import build_face, face_landmarks
from .lips import lip_line, lip_tube, teeth_arch
from .scripts import build_main, new_builder

__all__ = ["ARM_STAGES", "DEFAULT_COLORS", "ArmSpec", "Face", "FaceSpec", "arm_parameters",
           "build_arm", "build_face", "build_main", "capsule", "cylinder", "ellipsoid",
           "face_landmarks", "falloff", "fan", "grid_faces", "hair_shell", "lip_line", "lip_tube",
           "merge", "neck_parameters", "new_builder", "orient_closed", "revolve", "rot", "shell",
           "smoothstep", "sphere_cap", "sweep", "teeth_arch", "tube"]
