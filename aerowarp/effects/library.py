"""The built-in effects (thesis chapters 6-7). Each is a pure function of (material, protocol, structure, params).

| effect | law term it moves | thesis evidence |
|---|---|---|
| ``rate_dependent_bonds`` | ``bond_stiffness_scale``, ``bond_strength_scale``, ball ``kn``, ``ks`` | E 128 -> 160 -> 205 MPa at 0.0035, 0.035, 0.35 /s (§6.1, Fig. 19) |
| ``cryogenic_bonds`` | ``bond_stiffness_scale``, ``bond_strength_scale``, ball ``kn``, ``ks`` | E 450 MPa and premature failure at -196 °C, invariant 21..-55 °C (Fig. 20) |
| ``bond_plasticity`` | ``bond_yield_ratio`` | hysteresis and permanent set on unloading (Fig. 17) |
| ``granular_hardening`` | ``friction`` | slope of the granular regime past 60 % rises with friction (Fig. 32) |
| ``rolling_resistance`` | ``rolling_resistance`` | resistance of broken, rolling fragments in the plateau |
| ``densification_stiffening`` | ``contact_stiffening`` | loss of porosity and surface area, 261 -> 6 m²/g (Table 4) |
| ``prune_dead_ends`` | structure | dead ends fly off instead of the outer layer shattering (§6.3, Fig. 27; §7) |
| ``close_dead_ends`` | structure | "transform the dead-end particles to form loops" (§7) |
"""

from __future__ import annotations

import dataclasses
import math

import networkx as nx
import numpy as np

from ..config import param
from ..structure.graph import close_dead_ends, contact_graph, dead_ends, structure_contacts
from ..structure.structure import Structure
from .base import Effect, condition, register_effect, set_material

THESIS_REFERENCE_RATE_PER_S = 0.0035
"""The strain rate [1/s] of all the thesis's compression tests unless stated (§6.1)."""
LIQUID_NITROGEN_C = -196.0
"""The cryogenic test temperature [°C] of the thesis (Fig. 20, Table 5)."""


# --- rate-dependent bonds -------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class RateParams:
    exponent: float = param(0.0, unit="1", doc="m in E(rate) = E_ref (rate/rate_ref)^m; thesis Fig. 19 gives ~0.10", ge=0.0, le=0.5)
    reference_rate_per_s: float = param(THESIS_REFERENCE_RATE_PER_S, unit="1/s", doc="nominal strain rate at which the base model is calibrated", gt=0.0)
    strength_exponent_ratio: float = param(1.0, unit="1", doc="bond strength exponent as a multiple of the stiffness exponent", ge=0.0, le=3.0)
    contact_exponent_ratio: float = param(1.0, unit="1", doc="ball contact stiffness (kn, ks) exponent as a multiple of the bond one: the polymer coating forms the contacts too", ge=0.0, le=3.0)


def rate_factor(rate_per_s: float, params: RateParams) -> tuple[float, float]:
    """Stiffness and strength factors [1]: (rate/rate_ref)^m and (rate/rate_ref)^(m*ratio), a power-law viscoelastic crosslinker."""
    ratio = rate_per_s / params.reference_rate_per_s
    return ratio ** params.exponent, ratio ** (params.exponent * params.strength_exponent_ratio)


def _scaled_crosslinker(material, source: str, stiff: float, strong: float, contact: float):
    """Bond stiffness x stiff, bond strength x strong, ball contact stiffnesses kn, ks x contact."""
    return set_material(material, source, bond_stiffness_scale=material.bond_stiffness_scale * stiff,
                        bond_strength_scale=material.bond_strength_scale * strong,
                        kn_n_per_m=material.kn_n_per_m * contact, ks_n_per_m=material.ks_n_per_m * contact)


def _apply_rate(material, protocol, structure, params: RateParams):
    rate = condition(protocol, "strain_rate_per_s", "rate_dependent_bonds")
    stiff, strong = rate_factor(rate, params)
    contact = (rate / params.reference_rate_per_s) ** (params.exponent * params.contact_exponent_ratio)
    return _scaled_crosslinker(material, "effects.rate_dependent_bonds", stiff, strong, contact), structure


RATE_DEPENDENT_BONDS = register_effect(Effect(
    name="rate_dependent_bonds",
    meaning="viscoelastic crosslinker: bond stiffness and strength grow as a power of the nominal strain rate",
    params=RateParams, strength="exponent", probe=0.1, apply=_apply_rate,
    laws=("bond_stiffness_scale", "bond_strength_scale", "kn_n_per_m", "ks_n_per_m"), regimes=("elastic", "yield", "plateau", "densification"),
    conditions="tests whose strain_rate_per_s differs from reference_rate_per_s",
    shows_in=("rate_sweep",),
    acts_at=lambda protocol, params: float(getattr(protocol, "strain_rate_per_s", params.reference_rate_per_s)) != params.reference_rate_per_s,
))


# --- temperature-dependent bonds ------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class CryogenicParams:
    stiffening: float = param(0.0, unit="1", doc="fractional rise of bond stiffness at -196 °C; thesis Fig. 20: 450/128 - 1 = 2.5", ge=0.0, le=10.0)
    transition_c: float = param(-55.0, unit="°C", doc="no effect above this temperature (thesis: invariant from 21 to -55 °C)", gt=-273.15)
    strength_ratio: float = param(0.0, unit="1", doc="bond strength rises by this multiple of the stiffening; < 1 means the failure strain falls (embrittlement)", ge=0.0, le=1.0)
    contact_ratio: float = param(1.0, unit="1", doc="ball contact stiffness (kn, ks) rises by this multiple of the bond stiffening", ge=0.0, le=1.0)


def cryogenic_factor(temperature_c: float, params: CryogenicParams) -> tuple[float, float]:
    """Stiffness and strength factors [1]: 1 + s x and 1 + s r x, x = clip((T_t - T)/(T_t + 196 °C), 0, ..) the depth below the transition."""
    depth = max(0.0, (params.transition_c - temperature_c) / (params.transition_c - LIQUID_NITROGEN_C))
    return 1.0 + params.stiffening * depth, 1.0 + params.stiffening * params.strength_ratio * depth


def _apply_cryogenic(material, protocol, structure, params: CryogenicParams):
    stiff, strong = cryogenic_factor(condition(protocol, "temperature_c", "cryogenic_bonds"), params)
    contact = 1.0 + (stiff - 1.0) * params.contact_ratio
    return _scaled_crosslinker(material, "effects.cryogenic_bonds", stiff, strong, contact), structure


CRYOGENIC_BONDS = register_effect(Effect(
    name="cryogenic_bonds",
    meaning="the polymer crosslinker stiffens below its transition temperature while its strength lags: stiffer and more brittle at -196 °C",
    params=CryogenicParams, strength="stiffening", probe=1.0, apply=_apply_cryogenic,
    laws=("bond_stiffness_scale", "bond_strength_scale", "kn_n_per_m", "ks_n_per_m"), regimes=("elastic", "yield", "softening"),
    conditions="tests whose temperature_c is below transition_c",
    shows_in=("cryogenic",),
    acts_at=lambda protocol, params: float(getattr(protocol, "temperature_c", 21.0)) < params.transition_c,
))


# --- bond plasticity ------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class PlasticityParams:
    yield_ratio: float = param(1.0, unit="1", doc="bond yield stress as a fraction of its strength; the yielded bond breaks at the brittle failure deformation; 1 = brittle, no yield", gt=0.0, le=1.0)


def _apply_plasticity(material, protocol, structure, params: PlasticityParams):
    return set_material(material, "effects.bond_plasticity",
                        bond_yield_ratio=material.bond_yield_ratio * params.yield_ratio), structure


BOND_PLASTICITY = register_effect(Effect(
    name="bond_plasticity",
    meaning="bonds yield before they break (polymer chains slip): hysteresis loops and permanent set on unloading",
    params=PlasticityParams, strength="yield_ratio", probe=0.6, apply=_apply_plasticity,
    laws=("bond_yield_ratio",), regimes=("yield", "plateau", "unloading"),
    conditions="every test; seen most clearly on unloading",
    shows_in=("unloading", "room_temperature"),
))


# --- granular hardening ---------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class GranularParams:
    friction_increase: float = param(0.0, unit="1", doc="added Coulomb friction coefficient between particles once bonds break (thesis Fig. 32)", ge=0.0, le=2.0)


def _apply_granular(material, protocol, structure, params: GranularParams):
    return set_material(material, "effects.granular_hardening",
                        friction=material.friction + params.friction_increase), structure


GRANULAR_HARDENING = register_effect(Effect(
    name="granular_hardening",
    meaning="after the bonds break the material behaves like a granular packing whose hardening is set by friction (past ~60 % strain)",
    params=GranularParams, strength="friction_increase", probe=0.4, apply=_apply_granular,
    laws=("friction",), regimes=("plateau", "densification"),
    conditions="every test, in the regime where most bonds have broken",
    shows_in=("densification", "unloading"),
))


# --- rolling resistance ---------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class RollingParams:
    coefficient: float = param(0.0, unit="1", doc="rolling-resistance coefficient mu_r: torque limit mu_r * R * F_n", ge=0.0, le=1.0)


def _apply_rolling(material, protocol, structure, params: RollingParams):
    return set_material(material, "effects.rolling_resistance",
                        rolling_resistance=material.rolling_resistance + params.coefficient), structure


ROLLING_RESISTANCE = register_effect(Effect(
    name="rolling_resistance",
    meaning="broken fragments resist rolling over one another (irregular, sintered particle necks)",
    params=RollingParams, strength="coefficient", probe=0.1, apply=_apply_rolling,
    laws=("rolling_resistance",), regimes=("plateau", "densification"),
    conditions="every test, where unbonded contacts carry load",
    shows_in=("densification", "unloading"),
))


# --- densification stiffening ---------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class DensificationParams:
    coefficient: float = param(0.0, unit="1", doc="c in Kn (1 + c overlap/(R_A + R_B)): contacts stiffen as pores collapse (Table 4)", ge=0.0, le=1000.0)


def _apply_densification(material, protocol, structure, params: DensificationParams):
    return set_material(material, "effects.densification_stiffening",
                        contact_stiffening=material.contact_stiffening + params.coefficient), structure


DENSIFICATION_STIFFENING = register_effect(Effect(
    name="densification_stiffening",
    meaning="as pores collapse particles are squeezed together and their contacts stiffen (loss of surface area, Table 4)",
    params=DensificationParams, strength="coefficient", probe=20.0, apply=_apply_densification,
    laws=("contact_stiffening",), regimes=("densification",),
    conditions="every test, at large strain",
    shows_in=("densification", "surface_area"),
))


# --- structure: dead ends -------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class PruneParams:
    fraction: float = param(0.0, unit="1", doc="fraction of the dangling (dead-end) particles removed, outermost first; 1 removes them all", ge=0.0, le=1.0)


def prune_outermost(structure: Structure, fraction: float) -> Structure:
    """Remove ``fraction`` [1] of the dangling particles, those farthest (in contacts) from the 2-core first.

    At ``fraction = 1`` this leaves what :func:`aerowarp.structure.graph.prune_dead_ends` with
    ``mode="dangling"`` leaves (plus the isolated particles); in a loop-free aggregate the distance is
    measured from its most connected particle, and at most half of the particles are removed (a small
    DLCA aggregate is nearly loop-free, so almost all of it counts as dangling). Ties in distance go to
    the larger particle index.
    """
    contacts = structure_contacts(structure)
    found = dead_ends(structure.n, contacts)
    dangling = np.flatnonzero(found.dangling)
    count = int(math.floor(fraction * dangling.size))
    if count == 0:
        return structure
    graph = contact_graph(structure.n, contacts)
    core = np.flatnonzero(~found.dangling & ~found.isolated).tolist()
    if not core:  # a tree: measure from its most connected particle
        core = [int(np.argmax([graph.degree(i) for i in range(structure.n)]))]
    hops = nx.multi_source_dijkstra_path_length(graph, core)
    keep_core = set(core)
    order = sorted((i for i in dangling.tolist() if i not in keep_core), key=lambda i: (-hops.get(i, np.inf), -i))
    count = min(count, len(order), structure.n // 2)   # a nearly loop-free aggregate is mostly "dangling": keep half
    keep = np.ones(structure.n, bool)
    keep[order[:count]] = False
    new_index = np.cumsum(keep) - 1
    both = keep[contacts[:, 0]] & keep[contacts[:, 1]]
    metadata = dict(structure.metadata)
    metadata["pruned"] = {"mode": "dangling_outermost", "fraction": float(fraction), "removed": count, "n_before": structure.n}
    return dataclasses.replace(structure, positions=np.asarray(structure.positions)[keep], radii=np.asarray(structure.radii)[keep],
                               contacts=new_index[contacts[both]].reshape(-1, 2),
                               cluster=None if structure.cluster is None else np.asarray(structure.cluster)[keep],
                               metadata=metadata, merge_history=None)


def _apply_prune(material, protocol, structure, params: PruneParams):
    return material, (None if structure is None else prune_outermost(structure, params.fraction))


PRUNE_DEAD_ENDS = register_effect(Effect(
    name="prune_dead_ends",
    meaning="the real network has no load-free dead ends: remove the dangling branches that fly off the model (thesis §6.3, §7)",
    params=PruneParams, strength="fraction", probe=0.3, apply=_apply_prune,
    laws=("structure",), regimes=("elastic", "yield", "plateau"),
    conditions="every test", shows_in=("detachments", "room_temperature", "flexure"), touches_structure=True,
))


@dataclasses.dataclass(frozen=True)
class CloseParams:
    max_gap_fraction: float = param(0.0, unit="1", doc="a dead-end tip is bonded to a particle of its own cluster within this gap (fraction of the smaller radius)", ge=0.0, le=2.0)


def _apply_close(material, protocol, structure, params: CloseParams):
    return material, (None if structure is None else close_dead_ends(structure, max_gap_fraction=params.max_gap_fraction))


CLOSE_DEAD_ENDS = register_effect(Effect(
    name="close_dead_ends",
    meaning="dead-end tips are bonded back into loops, so they carry load instead of flying off (thesis §7)",
    params=CloseParams, strength="max_gap_fraction", probe=0.5, apply=_apply_close,
    laws=("structure",), regimes=("elastic", "yield", "plateau"),
    conditions="every test", shows_in=("detachments", "room_temperature", "flexure"), touches_structure=True,
))
