"""Effects as plug-ins: registry, parameter validation, null identity, pure-function maps (thesis §6.1-6.3)."""

import dataclasses

import numpy as np
import pytest

from aerowarp.config import param
from aerowarp.dem.params import Material
from aerowarp.effects import Effect, apply_effects, get_effect, list_effects, register_effect, unregister_effect
from aerowarp.effects.base import set_material
from aerowarp.effects.library import cryogenic_factor, prune_outermost, rate_factor, RateParams, CryogenicParams
from aerowarp.errors import InputError
from aerowarp.protocols.params import ProtocolParams
from aerowarp.scene import parse_scene
from aerowarp.structure.structure import Structure

BUILT_IN = {"rate_dependent_bonds", "cryogenic_bonds", "bond_plasticity", "granular_hardening", "rolling_resistance",
            "densification_stiffening", "prune_dead_ends", "close_dead_ends"}


def test_library_declares_every_builtin_with_units_bounds_and_null():
    names = {e.name for e in list_effects()}
    assert BUILT_IN <= names
    for name in BUILT_IN:
        effect = get_effect(name)
        described = effect.describe()
        assert described["unit"] and described["meaning"] and described["regimes"] and described["shows_in"]
        lo, hi = effect.strength_bounds
        assert lo <= effect.null <= hi and lo <= effect.probe <= hi and effect.probe != effect.null
        assert effect.is_null(effect.default_params())


def test_scene_effects_are_validated_by_each_effects_own_dataclass():
    scene = parse_scene({"effects": {"rate_dependent_bonds": {"exponent": 0.1}}}, "s.toml")
    assert scene.get("effects")["rate_dependent_bonds"].exponent == 0.1
    with pytest.raises(InputError, match="effects.rate_dependent_bonds.exponent"):
        parse_scene({"effects": {"rate_dependent_bonds": {"exponent": 0.9}}}, "s.toml")
    with pytest.raises(InputError, match="effects.no_such_effect"):
        parse_scene({"effects": {"no_such_effect": {}}}, "s.toml")
    with pytest.raises(InputError, match="effects.bond_plasticity.yield"):
        parse_scene({"effects": {"bond_plasticity": {"yield": 0.5}}}, "s.toml")


def test_rate_factor_reproduces_thesis_moduli():
    """E 128 -> 205 MPa over 100x the rate (Fig. 19): m = ln(205/128)/ln(100) = 0.102."""
    m = np.log(205 / 128) / np.log(100)
    stiff, strong = rate_factor(0.35, RateParams(exponent=m))
    assert stiff == pytest.approx(205 / 128)
    assert strong == pytest.approx(205 / 128)
    assert rate_factor(0.035, RateParams(exponent=m))[0] == pytest.approx(10 ** m)   # 162 MPa; thesis: 160


def test_cryogenic_factor_is_one_above_transition_and_full_at_liquid_nitrogen():
    params = CryogenicParams(stiffening=2.5, transition_c=-55.0, strength_ratio=0.0)
    assert cryogenic_factor(21.0, params) == (1.0, 1.0)
    assert cryogenic_factor(-55.0, params) == (1.0, 1.0)
    assert cryogenic_factor(-196.0, params)[0] == pytest.approx(3.5)     # 450/128 = 3.5 (Fig. 20)
    assert cryogenic_factor(-196.0, params)[1] == 1.0                   # strength lags: failure strain falls


def test_effects_map_material_purely_and_compose():
    material = Material()
    cold_fast = ProtocolParams(strain_rate_per_s=0.35, temperature_c=-196.0)
    scene = parse_scene({"effects": {"rate_dependent_bonds": {"exponent": 0.1},
                                     "cryogenic_bonds": {"stiffening": 1.0}}}, "s.toml")
    new, structure = apply_effects(scene, material, cold_fast, None)
    assert material.bond_stiffness_scale == 1.0           # input untouched
    assert new.bond_stiffness_scale == pytest.approx(100 ** 0.1 * 2.0)
    assert new.kn_n_per_m == pytest.approx(material.kn_n_per_m * 100 ** 0.1 * 2.0)
    plastic = parse_scene({"effects": {"bond_plasticity": {"yield_ratio": 0.6}, "rolling_resistance": {"coefficient": 0.1},
                                       "densification_stiffening": {"coefficient": 20.0},
                                       "granular_hardening": {"friction_increase": 0.3}}}, "s.toml")
    new, _ = apply_effects(plastic, material, ProtocolParams(), None)
    assert (new.bond_yield_ratio, new.rolling_resistance, new.contact_stiffening) == (0.6, 0.1, 20.0)
    assert new.friction == pytest.approx(material.friction + 0.3)


def test_every_effect_at_null_returns_its_inputs_unchanged():
    material, protocol = Material(), ProtocolParams(strain_rate_per_s=0.35, temperature_c=-196.0)
    structure = _chain_structure()
    for name in BUILT_IN:
        effect = get_effect(name)
        new_material, new_structure = effect.applied(material, protocol, structure, effect.default_params())
        assert new_material is material and new_structure is structure


def _chain_structure() -> Structure:
    """A triangle (a loop) with a dangling chain of three particles: dead ends 3, 4, 5."""
    r = 1e-9
    positions = np.array([[0, 0, 0], [2 * r, 0, 0], [r, 1.732 * r, 0], [4 * r, 0, 0], [6 * r, 0, 0], [8 * r, 0, 0]], float)
    contacts = np.array([[0, 1], [1, 2], [0, 2], [1, 3], [3, 4], [4, 5]])
    return Structure(positions=positions, radii=np.full(6, r), box=np.array([1e-7] * 3), contacts=contacts,
                     periodic=(False, False, False))


def test_prune_outermost_removes_tips_first():
    s = _chain_structure()
    assert prune_outermost(s, 0.34).n == 5          # one of three dangling particles: the tip (index 5)
    assert np.allclose(prune_outermost(s, 0.34).positions, s.positions[:5])
    assert prune_outermost(s, 1.0).n == 3           # all dangling particles: the loop is left
    assert prune_outermost(s, 1.0).contacts.tolist() == [[0, 1], [0, 2], [1, 2]]


def test_user_effect_registers_through_the_same_registry():
    @dataclasses.dataclass(frozen=True)
    class AgingParams:
        stiffening: float = param(0.0, unit="1", doc="fractional bond stiffening after ageing", ge=0.0, le=5.0)

    def apply(material, protocol, structure, params):
        return set_material(material, "effects.ageing", bond_stiffness_scale=material.bond_stiffness_scale * (1 + params.stiffening)), structure

    register_effect(Effect(name="test_ageing", meaning="bonds stiffen as the polymer ages", params=AgingParams,
                           strength="stiffening", probe=0.5, apply=apply, laws=("bond_stiffness_scale",),
                           regimes=("elastic",), conditions="every test", shows_in=("room_temperature",)))
    try:
        scene = parse_scene({"effects": {"test_ageing": {"stiffening": 0.5}}}, "s.toml")
        new, _ = apply_effects(scene, Material(), ProtocolParams(), None)
        assert new.bond_stiffness_scale == 1.5
        with pytest.raises(InputError, match="already registered"):
            register_effect(Effect(name="test_ageing", meaning="x", params=AgingParams, strength="stiffening", probe=0.5,
                                   apply=apply, laws=(), regimes=(), conditions="", shows_in=()))
    finally:
        unregister_effect("test_ageing")


def test_effect_contract_rejects_unknown_strength_and_regime():
    with pytest.raises(InputError, match="strength"):
        Effect(name="bad", meaning="", params=RateParams, strength="nope", probe=1.0, apply=None, laws=(), regimes=(),
               conditions="", shows_in=())
    with pytest.raises(InputError, match="regime"):
        Effect(name="bad", meaning="", params=RateParams, strength="exponent", probe=0.1, apply=None, laws=(),
               regimes=("squishy",), conditions="", shows_in=())
