"""Effects OUTSIDE the library, for the hidden-effect self-test only. Each lowers one material value by a fraction s:

- ``outside_ks_softening``: the ball shear stiffness ks falls.
- ``outside_shear_weak_bonds``: the bonds' shear strength falls below their tensile strength (thesis Table 7 sets
  the two equal); a neck that fails in shear first.
- ``outside_lubricated_platens``: the specimens were tested between lubricated platens, so the platen friction
  falls below the model's rough platens' (a test condition, not a material law).

Importing this module registers them (the self-test names it in ``AEROWARP_EFFECT_MODULES`` so that Dask workers
register them too). None is ever a diagnosis candidate: the self-test checks that data made with one are reported
as an unexplained residual rather than blamed on a library effect.
"""

from __future__ import annotations

import dataclasses

from ..config import param
from ..effects.base import Effect, register_effect, set_material
from .selftest import LUBRICATED_PLATENS, OUTSIDE, SHEAR_WEAK_BONDS


@dataclasses.dataclass(frozen=True)
class KsParams:
    softening: float = param(0.0, unit="1", doc="fractional fall of the ball shear stiffness ks", ge=0.0, lt=1.0)


@dataclasses.dataclass(frozen=True)
class ShearWeakParams:
    weakening: float = param(0.0, unit="1", doc="fractional fall of the bond shear strength tau_c (Eq. 4)", ge=0.0, lt=1.0)


@dataclasses.dataclass(frozen=True)
class LubricationParams:
    # frictionless platens are a real test condition: the bound 1 is closed
    lubrication: float = param(0.0, unit="1", doc="fractional fall of the ball-platen friction coefficient", ge=0.0, le=1.0)


def _lowering(name: str, field: str, params: type, meaning: str, probe: float, regime: str) -> Effect:
    """The effect ``name`` that multiplies the material value ``field`` by (1 - s), s the one parameter [1] of the
    (module-level, so picklable) dataclass ``params``."""
    strength = dataclasses.fields(params)[0].name

    def apply(material, protocol, structure, values):
        lowered = getattr(material, field) * (1.0 - getattr(values, strength))
        return set_material(material, f"effects.{name}", **{field: lowered}), structure

    return Effect(name=name, meaning=f"{meaning} (not a library candidate)", params=params, strength=strength, probe=probe,
                  apply=apply, laws=(field,), regimes=(regime,), conditions="every test", shows_in=("room_temperature",))


OUTSIDE_EFFECTS = {effect.name: register_effect(effect, replace=True) for effect in (
    _lowering(OUTSIDE, "ks_n_per_m", KsParams, "ball shear stiffness ks softens", 0.6, "plateau"),
    _lowering(SHEAR_WEAK_BONDS, "bond_shear_strength_pa", ShearWeakParams,
              "bond shear strength falls below the tensile strength", 0.6, "yield"),
    _lowering(LUBRICATED_PLATENS, "wall_friction", LubricationParams, "lubricated platens: the platen friction falls", 0.8,
              "densification"),
)}
"""{name: effect} of the effects outside the library, registered on import."""
