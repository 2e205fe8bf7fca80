"""Plain JSON data from results: the one converter every JSON file and JSON line of the package goes through."""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any, Mapping

import numpy as np


def jsonable(value: Any, keep_nan: bool = False) -> Any:
    """``value`` as plain JSON data: dataclasses and mappings as dicts with string keys, tuples, arrays and
    sets as lists (sets sorted), numpy scalars as Python numbers, other objects as their ``str``.

    NaN and infinities become None (null: JSON has neither), unless ``keep_nan`` (the run records that
    only Python reads back, where a missing value must stay a float)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return jsonable({f.name: getattr(value, f.name) for f in dataclasses.fields(value)}, keep_nan)
    if isinstance(value, Mapping):
        return {str(k): jsonable(v, keep_nan) for k, v in value.items()}
    if isinstance(value, (set, frozenset)):
        return [jsonable(v, keep_nan) for v in sorted(value)]
    if isinstance(value, (list, tuple, np.ndarray)):
        return [jsonable(v, keep_nan) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return value if keep_nan or math.isfinite(value) else None
    if isinstance(value, (str, int, bool)) or value is None:
        return value
    return str(value)


def dumps(value: Any, **options) -> str:
    """Strict JSON text of :func:`jsonable` ``(value)`` (``json.dumps`` options such as ``indent`` pass through)."""
    return json.dumps(jsonable(value), allow_nan=False, **options)
