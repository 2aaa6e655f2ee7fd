"""The domain: five microwave ovens."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Oven:
    key: str  # oven1 ...: the name of its target and canvas tag
    name: str  # what people call it ("the Chef")
    price: int  # euros
    power: int  # watts
    volume: int  # litres
    defrost: bool
    grill: bool
    convection: bool
    colour: str  # body colour on the panel

    @property
    def features(self) -> list[str]:
        return [f for f, on in (("defrost", self.defrost), ("a grill", self.grill),
                                ("convection", self.convection)) if on]


OVENS = (
    Oven("oven1", "Compact", 79, 700, 20, True, False, False, "#e8e8e4"),
    Oven("oven2", "Family", 129, 900, 25, True, True, False, "#c9d6e3"),
    Oven("oven3", "Chef", 249, 1200, 32, True, True, True, "#3a3f47"),
    Oven("oven4", "Studio", 59, 600, 17, False, False, False, "#d94f3d"),
    Oven("oven5", "Grand", 329, 1100, 42, True, False, True, "#b8b0a2"),
)

BY_KEY = {o.key: o for o in OVENS}
BY_NAME = {o.name.lower(): o for o in OVENS}
