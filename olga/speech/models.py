"""Co-articulation models: the contract and the registry.

A model is an object with ``name: str`` and ``tracks(utterance, rate=200.0, smoothing=None)
-> {param: Track}`` (``smoothing``: the co-articulation control, ``rules.smoothing_factor``)
giving the seven standard articulation parameters (``olga.speech.rules.PARAMETERS``; degrees
for ``jaw_rotation``, percent for the rest) over ``[0, utterance.duration]``.  Both models read
the same target tables; adding a model is adding a module and a row below.
"""

from __future__ import annotations

import importlib

from olga.errors import OlgaError

#: model name -> (module, class)
MODELS: dict[str, tuple[str, str]] = {
    "rules": ("olga.speech.rules", "RulesModel"),
    "cohen-massaro": ("olga.speech.cohen_massaro", "CohenMassaroModel"),
}
DEFAULT_MODEL = "rules"

_instances: dict[str, object] = {}


def register(name: str, module: str, cls: str) -> None:
    MODELS[name] = (module, cls)
    _instances.pop(name, None)


def model_names() -> list[str]:
    return list(MODELS)


def get_model(name: str = DEFAULT_MODEL):
    """The (shared) model called ``name``: ``"rules"`` or ``"cohen-massaro"``."""
    if name not in _instances:
        try:
            module, cls = MODELS[name]
        except KeyError:
            raise OlgaError(
                f"unknown co-articulation model {name!r}: available are {', '.join(MODELS)}"
            ) from None
        _instances[name] = getattr(importlib.import_module(module), cls)()
    return _instances[name]
