"""Typed, documented parameter tables: frozen dataclasses read from TOML tables.

Each section of a scene (structure, material, protocol, ...) is a frozen dataclass whose fields
are declared with :func:`param`, which records the unit, a one-line meaning and the bounds.
:func:`from_table` turns a TOML table into such a dataclass and refuses unknown keys, wrong types
and out-of-range values with an :class:`~aerowarp.errors.InputError` that names the field.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from typing import Any, Mapping

from .errors import InputError

_MISSING = dataclasses.MISSING


def param(default: Any = _MISSING, *, unit: str, doc: str, gt: float | None = None,
          ge: float | None = None, le: float | None = None, lt: float | None = None,
          choices: tuple | None = None, length: int | None = None):
    """A dataclass field with its unit ("m", "Pa", "N/m", "1" for dimensionless), meaning and bounds."""
    meta = dict(unit=unit, doc=doc, gt=gt, ge=ge, le=le, lt=lt, choices=choices, length=length)
    if isinstance(default, list):
        default = tuple(default)
    return dataclasses.field(default=default, metadata=meta)


def _type_name(tp) -> str:
    return getattr(tp, "__name__", str(tp))


def _coerce(value: Any, tp, source: str, name: str, length: int | None):
    """Check ``value`` against the annotation ``tp``; ints are accepted where floats are expected."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(tp)
        if value is None and type(None) in options:
            return None
        last_error = None
        for option in options:
            if option is type(None):
                continue
            try:
                return _coerce(value, option, source, name, length)
            except InputError as error:
                last_error = error
        raise last_error
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise InputError(source, name, f"expected a list, got {value!r}", f"write {name} = [ ... ]")
        if length is not None and len(value) != length:
            raise InputError(source, name, f"expected {length} values, got {len(value)}",
                             f"give exactly {length} values")
        item_type = typing.get_args(tp)[0]
        return tuple(_coerce(v, item_type, source, name, None) for v in value)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(source, name, f"expected a number, got {value!r}", "write a plain number in SI units")
        value = float(value)
        if not math.isfinite(value) and not math.isinf(value):
            raise InputError(source, name, "is NaN", "write a finite number")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(source, name, f"expected an integer, got {value!r}", "write a whole number")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise InputError(source, name, f"expected true or false, got {value!r}", "write true or false")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise InputError(source, name, f"expected a string, got {value!r}", 'write a quoted string')
        return value
    return value


def _check_bounds(value: Any, meta: Mapping, source: str, name: str):
    values = value if isinstance(value, tuple) else (value,)
    unit = meta.get("unit", "")
    for v in values:
        if v is None:
            continue
        if meta.get("choices") is not None and v not in meta["choices"]:
            raise InputError(source, name, f"{v!r} is not one of {list(meta['choices'])}",
                             f"choose one of {list(meta['choices'])}")
        if not isinstance(v, (int, float)) or isinstance(v, bool):
            continue
        for key, ok, word in (("gt", lambda a, b: a > b, ">"), ("ge", lambda a, b: a >= b, ">="),
                              ("lt", lambda a, b: a < b, "<"), ("le", lambda a, b: a <= b, "<=")):
            bound = meta.get(key)
            if bound is not None and not ok(v, bound):
                raise InputError(source, name, f"{v!r} {unit} is out of range (must be {word} {bound})",
                                 f"give a value {word} {bound} {unit}".rstrip())


def from_table(cls, table: Mapping[str, Any] | None, source: str, section: str = ""):
    """Build the frozen dataclass ``cls`` from a TOML table, validating every field."""
    table = dict(table or {})
    prefix = f"{section}." if section else ""
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(table) - set(fields))
    if unknown:
        raise InputError(source, prefix + unknown[0], "is not a known parameter",
                         f"remove it, or use one of: {', '.join(sorted(fields))}")
    values = {}
    for name, f in fields.items():
        full = prefix + name
        if name in table:
            value = _coerce(table[name], hints[name], source, full, f.metadata.get("length"))
        elif f.default is not _MISSING:
            value = f.default
        elif f.default_factory is not _MISSING:
            value = f.default_factory()
        else:
            raise InputError(source, full, "is required", f"add {full} = ... ({f.metadata.get('doc', '')})")
        _check_bounds(value, f.metadata, source, full)
        values[name] = value
    instance = cls(**values)
    validate = getattr(instance, "validate", None)
    if validate is not None:
        validate(source, prefix)
    return instance


def replace(instance, source: str, section: str = "", **changes):
    """``dataclasses.replace`` with the same validation as :func:`from_table`."""
    table = {f.name: getattr(instance, f.name) for f in dataclasses.fields(instance) if f.init}
    table.update(changes)
    return from_table(type(instance), table, source, section)


def to_table(instance) -> dict:
    """The TOML-ready table of a parameter dataclass (tuples become lists)."""
    out = {}
    for f in dataclasses.fields(instance):
        value = getattr(instance, f.name)
        if value is None:
            continue
        out[f.name] = list(value) if isinstance(value, tuple) else value
    return out


def describe(cls) -> list[tuple[str, str, str, Any]]:
    """(name, unit, meaning, default) for each field: for docs and ``--help`` texts."""
    rows = []
    for f in dataclasses.fields(cls):
        default = None if f.default is _MISSING else f.default
        rows.append((f.name, f.metadata.get("unit", ""), f.metadata.get("doc", ""), default))
    return rows
