"""Rigging a static head mesh from a few landmarks: the standard parameter set
(docs/parameters.md), a mouth inside, and the checks that prove the closure guarantees.

Stages and data: :mod:`olga.rig.rigger` (docs/rigging.md).  ``olga rig MESH -o face.glb
--landmarks L.json`` is the command line; ``olga check --rig`` re-runs the checks.
"""

from __future__ import annotations

__all__ = ["rig", "RigError"]


def rig(character, given=None, name=None):
    from olga.rig.rigger import rig as _rig

    return _rig(character, given, name)


def __getattr__(name):
    if name == "RigError":
        from olga.rig.rigger import RigError

        return RigError
    raise AttributeError(name)
