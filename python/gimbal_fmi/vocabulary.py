"""Both FMUs' parameters as their models declare them (the Rust declarations behind the FMUs'
variables, the command line's `--set` and the parameter files): `PARAMETERS`, and the typed ids
`PlantParam` and `ControllerParam` whose values are the dotted names, so that Python code names a
parameter by its id (`PlantParam.FRICTION_VISCOUS.value` is the FMU's `friction.viscous`)
instead of spelling it.
"""

from __future__ import annotations

import enum
import re
from dataclasses import dataclass

from . import _native


@dataclass(frozen=True)
class Parameter:
    """One parameter as its model declares it (SI units)."""

    #: The FMU that has it: GimbalAzimuthPlant or GimbalRateController.
    model: str
    #: Its typed id in the code (FrictionViscous).
    id: str
    #: Its dotted name, the FMU's variable.
    name: str
    #: real, integer, boolean or choice.
    kind: str
    #: A choice's value names, value 1 first.
    choices: tuple[str, ...]
    #: The SI unit, if any.
    unit: str | None
    #: The unit a user reads it in, if another.
    display_unit: str | None
    #: The lowest value the physics allows.
    min: float | None
    #: The highest value the physics allows.
    max: float | None
    #: What it is.
    doc: str


#: Every parameter of the plant FMU, then of the controller FMU, in declaration order.
PARAMETERS: tuple[Parameter, ...] = tuple(
    Parameter(**{**p, "choices": tuple(p["choices"])}) for p in _native.parameters())


def _member(code_id: str) -> str:
    """The Python name of a typed id: FrictionViscous -> FRICTION_VISCOUS."""
    return re.sub(r"(?<=[a-z0-9])(?=[A-Z])", "_", code_id).upper()


def _ids(name: str, model: str) -> type[enum.Enum]:
    """The typed ids of `model`'s parameters, made from its declaration (hence no literal
    members for a type checker to see)."""
    members = [(_member(p.id), p.name) for p in PARAMETERS if p.model == model]
    return enum.Enum(name, members)  # type: ignore[misc,return-value]


#: The plant's parameters by id; each member's value is its dotted name.
PlantParam = _ids("PlantParam", "GimbalAzimuthPlant")
#: The controller's parameters by id; each member's value is its dotted name.
ControllerParam = _ids("ControllerParam", "GimbalRateController")
