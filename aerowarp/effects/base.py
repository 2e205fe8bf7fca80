"""The effect contract and the effect registry.

An *effect* is an optional physical mechanism that the core laws lack (thesis §6.1-6.3: strain-rate
and temperature dependence, hysteresis on unloading, granular hardening past 60 % strain, dead ends).
Each effect is a pure function

    apply(material, protocol, structure, params) -> (material', structure')

that maps the DEM's micro-parameters (the ``[material]`` dataclass), the test conditions (the
``[protocol]`` dataclass: ``strain_rate_per_s`` [1/s], ``temperature_c`` [°C]) and the structure to
new ones. It never touches the kernels: the DEM builds in the optional law terms (rolling
resistance, bond yield, contact stiffening, global bond scales) with null values, and an effect moves
them off null.

Each effect declares
- its ``name`` and physical ``meaning``;
- ``params``: a frozen dataclass of its parameters declared with :func:`aerowarp.config.param`
  (SI unit, bounds, meaning); one of them, ``strength``, switches it on; at ``null`` (the field's
  default) the effect changes nothing, and :meth:`Effect.applied` then returns its inputs untouched;
- ``probe``: a typical strength, used by the diagnosis to compute the effect's signature;
- where it acts: ``laws`` (the law terms it moves), ``regimes`` (the strain regimes it changes),
  ``conditions`` (in words) and ``acts_at(protocol, params)`` (False where the effect is exactly
  null at a test's conditions, so that test needs no extra simulation);
- ``shows_in``: the test designs in which it leaves a trace (keys of :data:`TEST_DESIGNS`), used to
  name the extra test that separates two effects the data cannot tell apart.

Register your own with :func:`register_effect` (``docs/effects.md`` has a worked example).
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import os
from pathlib import Path
from typing import Any, Callable, Mapping

from ..config import from_table, replace as replace_params
from ..errors import InputError

REGIMES = ("elastic", "yield", "plateau", "densification", "softening", "unloading")
"""Strain regimes that :mod:`aerowarp.fit.regimes` detects in a curve."""

TEST_DESIGNS = {
    "rate_sweep": "compression at 10x and 100x the reference strain rate (thesis Fig. 19)",
    "cryogenic": "compression at -196 °C (thesis Fig. 20)",
    "unloading": "cyclic compression with unloading at 30 % and 60 % strain (thesis Fig. 17)",
    "densification": "compression past 60 % strain, into the granular regime (thesis Fig. 32)",
    "surface_area": "BET specific surface area after unloading from 30, 45 and 77 % strain (thesis Table 4)",
    "detachments": "a count of fragments flying off the specimen (detachment events, thesis Fig. 27)",
    "room_temperature": "compression at the reference rate and room temperature",
    "flexure": "three-point bending to failure, a tension-dominated failure (thesis §6.2, Table 5)",
}
"""Test designs an effect can show in; the diagnosis proposes them to separate ambiguous effects."""

ApplyFunction = Callable[[Any, Any, Any, Any], tuple[Any, Any]]


@dataclasses.dataclass(frozen=True)
class Effect:
    """One optional physical effect (see the module docstring for the contract)."""

    name: str
    meaning: str
    params: type
    strength: str
    probe: float
    apply: ApplyFunction
    laws: tuple[str, ...]
    regimes: tuple[str, ...]
    conditions: str
    shows_in: tuple[str, ...]
    acts_at: Callable[[Any, Any], bool] = lambda protocol, params: True
    touches_structure: bool = False

    def __post_init__(self):
        fields = {f.name: f for f in dataclasses.fields(self.params)}
        if self.strength not in fields:
            raise InputError(f"effect {self.name}", "strength", f"'{self.strength}' is not a parameter of {self.params.__name__}",
                             f"name one of {sorted(fields)}")
        unknown = sorted(set(self.regimes) - set(REGIMES))
        if unknown:
            raise InputError(f"effect {self.name}", "regimes", f"{unknown[0]!r} is not a regime", f"use some of {list(REGIMES)}")
        unknown = sorted(set(self.shows_in) - set(TEST_DESIGNS))
        if unknown:
            raise InputError(f"effect {self.name}", "shows_in", f"{unknown[0]!r} is not a test design", f"use some of {list(TEST_DESIGNS)}")

    @property
    def null(self) -> float:
        """The strength at which the effect changes nothing (the strength field's default)."""
        return self.strength_field.default

    @property
    def strength_field(self) -> dataclasses.Field:
        return {f.name: f for f in dataclasses.fields(self.params)}[self.strength]

    @property
    def strength_bounds(self) -> tuple[float, float]:
        """(lower, upper) bounds of the strength, from its declared ``ge``/``gt``/``le``/``lt``: a closed interval
        of valid values, an open bound (``gt``, ``lt``) moved 1 % of the way towards the null value."""
        meta = self.strength_field.metadata

        def bound(closed, open_, infinite):
            if meta.get(closed) is not None:
                return float(meta[closed])
            if meta.get(open_) is not None:
                edge = float(meta[open_])
                return edge + 0.01 * (self.null - edge)
            return infinite

        return bound("ge", "gt", float("-inf")), bound("le", "lt", float("inf"))

    @property
    def unit(self) -> str:
        return self.strength_field.metadata.get("unit", "")

    def default_params(self):
        """The parameters at their defaults: the strength at null."""
        return from_table(self.params, {}, f"effect {self.name}", f"effects.{self.name}")

    def with_strength(self, value: float, params=None):
        """``params`` (default: the defaults) with the strength set to ``value``, validated."""
        params = self.default_params() if params is None else params
        return replace_params(params, f"effect {self.name}", f"effects.{self.name}", **{self.strength: float(value)})

    def is_null(self, params) -> bool:
        return getattr(params, self.strength) == self.null

    def applied(self, material, protocol, structure, params):
        """``apply`` with the null guarantee: at the null strength the inputs come back unchanged."""
        if self.is_null(params):
            return material, structure
        return self.apply(material, protocol, structure, params)

    def describe(self) -> dict:
        """A JSON-ready description: name, meaning, parameters with units and bounds, where it acts."""
        from ..config import describe
        return {"name": self.name, "meaning": self.meaning, "strength": self.strength, "null": self.null,
                "probe": self.probe, "unit": self.unit, "bounds": list(self.strength_bounds),
                "laws": list(self.laws), "regimes": list(self.regimes), "conditions": self.conditions,
                "shows_in": list(self.shows_in),
                "parameters": [dict(name=n, unit=u, meaning=m, default=d) for n, u, m, d in describe(self.params)]}


_REGISTRY: dict[str, Effect] = {}
_BUILTINS_LOADED = False
PLUGIN_ENV = "AEROWARP_EFFECT_MODULES"
"""Environment variable: ``os.pathsep``-separated module names or ``.py`` paths to import for custom effects."""


def register_effect(effect: Effect, replace: bool = False) -> Effect:
    """Add ``effect`` to the registry (returns it, so it can decorate a module-level definition)."""
    if not isinstance(effect, Effect):
        raise InputError("register_effect", "effect", f"expected an Effect, got {type(effect).__name__}",
                         "build it with aerowarp.effects.Effect(...)")
    if effect.name in _REGISTRY and not replace and _REGISTRY[effect.name] is not effect:
        raise InputError("register_effect", effect.name, "is already registered", "choose another name, or pass replace=True")
    _REGISTRY[effect.name] = effect
    return effect


def unregister_effect(name: str) -> None:
    """Remove a registered effect (for effects registered only to generate data)."""
    _REGISTRY.pop(name, None)


def _ensure_loaded() -> None:
    global _BUILTINS_LOADED
    if not _BUILTINS_LOADED:
        _BUILTINS_LOADED = True
        importlib.import_module(".library", __package__)
        for item in filter(None, os.environ.get(PLUGIN_ENV, "").split(os.pathsep)):
            load_plugin(item)


def load_plugin(spec: str) -> None:
    """Import a module (dotted name or ``.py`` path) that registers effects."""
    path = Path(spec)
    if spec.endswith(".py"):
        if not path.is_file():
            raise InputError(spec, None, "effect plug-in file not found", "check the path of --plugin")
        module_spec = importlib.util.spec_from_file_location(f"aerowarp_plugin_{path.stem}", path)
        module = importlib.util.module_from_spec(module_spec)
        module_spec.loader.exec_module(module)
    else:
        try:
            importlib.import_module(spec)
        except ImportError as error:
            raise InputError(spec, None, f"cannot import the effect plug-in ({error})", "give a module name or a .py path") from error


def get_effect(name: str, source: str = "effects") -> Effect:
    """The registered effect called ``name``; an InputError listing the known ones otherwise."""
    _ensure_loaded()
    if name not in _REGISTRY:
        raise InputError(source, name, "is not a known effect", f"use one of: {', '.join(sorted(_REGISTRY))}, or register it")
    return _REGISTRY[name]


def list_effects() -> list[Effect]:
    """Every registered effect, built-ins first, in registration order."""
    _ensure_loaded()
    return list(_REGISTRY.values())


def set_material(material, source: str, **values):
    """``dataclasses.replace(material, ...)``, with an error naming a law term the DEM does not have."""
    names = {f.name for f in dataclasses.fields(material)}
    missing = sorted(set(values) - names)
    if missing:
        raise InputError(source, f"material.{missing[0]}", f"is not a [material] law term of this DEM ({type(material).__name__})",
                         "this effect needs that law term in aerowarp/dem/params.py")
    return dataclasses.replace(material, **values)


def condition(protocol, name: str, source: str) -> float:
    """A test condition (``strain_rate_per_s`` [1/s] or ``temperature_c`` [°C]) read from the protocol."""
    value = getattr(protocol, name, None)
    if value is None:
        raise InputError(source, f"protocol.{name}", "is needed by this effect but the protocol has none",
                         f"set protocol.{name}")
    return float(value)


def parse_effects_table(table: Mapping[str, Any], source: str, section: str = "effects") -> dict:
    """Validate ``[effects.NAME]`` tables into {name: params}, each by its effect's own dataclass."""
    if not isinstance(table, Mapping):
        raise InputError(source, section, "must be a table of tables", f"write [{section}.rate_dependent_bonds] exponent = 0.1")
    out = {}
    known = {effect.name for effect in list_effects()}
    for name, sub in table.items():
        if name not in known:
            raise InputError(source, f"{section}.{name}", "is not a known effect",
                             f"use one of: {', '.join(sorted(known))}, or register it (docs/effects.md)")
        effect = get_effect(name, source)
        if not isinstance(sub, Mapping):
            raise InputError(source, f"{section}.{name}", "must be a table", f"write [{section}.{name}] {effect.strength} = {effect.probe}")
        out[name] = from_table(effect.params, sub, source, f"{section}.{name}")
    return out


class EffectsSection(dict):
    """The scene's ``[effects]`` section: {effect name: validated params}, in file order.

    A table of tables rather than one dataclass, so :func:`aerowarp.scene.parse_scene` builds it
    with :meth:`from_scene_table` instead of :func:`aerowarp.config.from_table`.
    """

    @classmethod
    def from_scene_table(cls, table: Mapping[str, Any], source: str, section: str = "effects") -> "EffectsSection":
        return cls(parse_effects_table(table, source, section))

    def to_table(self) -> dict:
        """The TOML-ready ``[effects.*]`` tables."""
        from ..config import to_table
        return {name: to_table(params) for name, params in self.items()}
