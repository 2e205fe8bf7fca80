"""Effects OUTSIDE the library, for the hidden-effect self-test only.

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


def _apply_ks(material, protocol, structure, params: KsParams):
    return set_material(material, f"effects.{OUTSIDE}", ks_n_per_m=material.ks_n_per_m * (1.0 - params.softening)), structure


@dataclasses.dataclass(frozen=True)
class ShearWeakParams:
    weakening: float = param(0.0, unit="1", doc="fractional fall of the bond shear strength tau_c (Eq. 4)", ge=0.0, lt=1.0)


def _apply_shear_weak(material, protocol, structure, params: ShearWeakParams):
    weaker = material.bond_shear_strength_pa * (1.0 - params.weakening)
    return set_material(material, f"effects.{SHEAR_WEAK_BONDS}", bond_shear_strength_pa=weaker), structure


@dataclasses.dataclass(frozen=True)
class LubricationParams:
    lubrication: float = param(0.0, unit="1", doc="fractional fall of the ball-platen friction coefficient", ge=0.0, le=1.0)


def _apply_lubrication(material, protocol, structure, params: LubricationParams):
    smoother = material.wall_friction * (1.0 - params.lubrication)
    return set_material(material, f"effects.{LUBRICATED_PLATENS}", wall_friction=smoother), structure


OUTSIDE_EFFECTS = {effect.name: register_effect(effect, replace=True) for effect in (
    Effect(name=OUTSIDE, meaning="ball shear stiffness ks softens (not a library candidate)", params=KsParams,
           strength="softening", probe=0.6, apply=_apply_ks, laws=("ks_n_per_m",), regimes=("plateau",),
           conditions="every test", shows_in=("room_temperature",)),
    Effect(name=SHEAR_WEAK_BONDS, meaning="bond shear strength falls below the tensile strength (not a library candidate)",
           params=ShearWeakParams, strength="weakening", probe=0.6, apply=_apply_shear_weak,
           laws=("bond_shear_strength_pa",), regimes=("yield",), conditions="every test", shows_in=("room_temperature",)),
    Effect(name=LUBRICATED_PLATENS, meaning="lubricated platens: the platen friction falls (not a library candidate)",
           params=LubricationParams, strength="lubrication", probe=0.8, apply=_apply_lubrication,
           laws=("wall_friction",), regimes=("densification",), conditions="every test", shows_in=("room_temperature",)),
)}
"""{name: effect} of the effects outside the library, registered on import."""
