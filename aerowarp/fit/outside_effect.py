"""An effect OUTSIDE the library, for the hidden-effect self-test only: the ball shear stiffness ks softens.

Importing this module registers it (the self-test names it in ``AEROWARP_EFFECT_MODULES`` so that Dask
workers register it too). It is never a diagnosis candidate: the self-test checks that data made with
it are reported as an unexplained residual rather than blamed on a library effect.
"""

from __future__ import annotations

import dataclasses

from ..config import param
from ..effects.base import Effect, register_effect, set_material
from .selftest import OUTSIDE


@dataclasses.dataclass(frozen=True)
class KsParams:
    softening: float = param(0.0, unit="1", doc="fractional fall of the ball shear stiffness ks", ge=0.0, lt=1.0)


def _apply_ks(material, protocol, structure, params: KsParams):
    return set_material(material, f"effects.{OUTSIDE}", ks_n_per_m=material.ks_n_per_m * (1.0 - params.softening)), structure


OUTSIDE_EFFECT = register_effect(Effect(
    name=OUTSIDE, meaning="ball shear stiffness ks softens (not a library candidate)", params=KsParams,
    strength="softening", probe=0.6, apply=_apply_ks, laws=("ks_n_per_m",), regimes=("plateau",),
    conditions="every test", shows_in=("room_temperature",)), replace=True)
