"""A run's result, written to a folder and read back the same way.

Folder contract (``ARCHITECTURE.md``):
- ``curve.csv``: one row per logged step; columns ``step, time_s, strain, stress_pa, ...``
  (compression positive), the same table that the rerun stream and the comparison use;
- ``events.csv``: ``kind, step, strain, i, j, mode, x_m, y_m, z_m, size`` (kind is
  ``bond_break`` or ``detachment``; unused fields are empty);
- ``summary.json``: scalar results (``modulus_pa``, ``strength_pa``, ...), the scene and the seed.
"""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError
from .jsonable import dumps

EVENT_COLUMNS = ("kind", "step", "strain", "i", "j", "mode", "x_m", "y_m", "z_m", "size")


@dataclasses.dataclass
class Result:
    """``curve``: column name -> 1-D array; ``events``: one dict per event (EVENT_COLUMNS);
    ``summary``: JSON-ready scalars and metadata."""

    curve: dict[str, np.ndarray]
    events: list[dict[str, Any]]
    summary: dict[str, Any]

    def write(self, folder: Path) -> None:
        """Write curve.csv, events.csv and summary.json into an existing folder."""
        folder = Path(folder)
        columns = list(self.curve)
        rows = np.column_stack([np.asarray(self.curve[c], dtype=np.float64) for c in columns]) if columns else np.zeros((0, 0))
        with open(folder / "curve.csv", "w", newline="") as handle:
            handle.write(",".join(columns) + "\n")
            for row in rows:
                handle.write(",".join(repr(float(v)) for v in row) + "\n")
        with open(folder / "events.csv", "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=EVENT_COLUMNS)
            writer.writeheader()
            for event in self.events:
                writer.writerow({k: event.get(k, "") for k in EVENT_COLUMNS})
        with open(folder / "summary.json", "w") as handle:
            handle.write(dumps(self.summary, indent=2, sort_keys=True))
            handle.write("\n")


def read_result(folder: Path) -> Result:
    """Read a result folder written by :meth:`Result.write` (or by hand, in the same format)."""
    folder = Path(folder)
    for name in ("curve.csv", "summary.json"):
        if not (folder / name).is_file():
            raise InputError(str(folder), name, "is missing from the result folder",
                             "give a folder written by 'aerowarp run'")
    with open(folder / "curve.csv") as handle:
        header = handle.readline().strip().split(",")
    data = np.loadtxt(folder / "curve.csv", delimiter=",", skiprows=1, ndmin=2)
    curve = {name: data[:, k] if data.size else np.zeros(0) for k, name in enumerate(header)}
    events = []
    if (folder / "events.csv").is_file():
        with open(folder / "events.csv", newline="") as handle:
            for row in csv.DictReader(handle):
                events.append({k: _parse_cell(v) for k, v in row.items()})
    summary = json.loads((folder / "summary.json").read_text())
    return Result(curve, events, summary)


def _parse_cell(text: str):
    if text == "":
        return None
    try:
        number = float(text)
    except ValueError:
        return text
    return int(number) if number.is_integer() and "." not in text and "e" not in text.lower() else number
