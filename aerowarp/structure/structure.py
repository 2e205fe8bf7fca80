"""The Structure: particle positions, radii and the periodic box, with its file format.

File contract (``.npz``), see ``ARCHITECTURE.md``:
``positions`` (N,3) [m], ``radii`` (N,) [m], ``box`` (3,) [m] (the box spans 0..box), optional
``contacts`` (M,2) int, ``cluster`` (N,) int, ``periodic`` (3,) bool, ``merge_history`` (K,2)
(cluster size [1], radius of gyration [m] of each cluster formed by a DLCA merge) and ``metadata``
(a JSON string with the generator's parameters and seed). Files written elsewhere (the YADE peer's
packings, for example) need only the first three; a file without ``periodic`` is a free,
non-periodic box.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..outputs import atomic_file


@dataclasses.dataclass(frozen=True)
class Structure:
    """Spheres in a box. ``positions`` [m] (N,3), ``radii`` [m] (N,), ``box`` [m] (3,).

    ``contacts`` (M,2) are index pairs that touch (the DLCA merge contacts and every pair within
    the generator's gap tolerance); ``cluster`` (N,) labels the aggregate each sphere belongs to;
    ``periodic`` says along which axes the box wraps.
    """

    positions: np.ndarray
    radii: np.ndarray
    box: np.ndarray
    contacts: np.ndarray | None = None
    cluster: np.ndarray | None = None
    periodic: tuple[bool, bool, bool] = (True, True, True)
    metadata: dict = dataclasses.field(default_factory=dict)
    merge_history: np.ndarray | None = None

    @property
    def n(self) -> int:
        return int(self.positions.shape[0])

    def save(self, path: Path, overwrite: bool = False) -> None:
        """Write the ``.npz`` file atomically; refuses to replace an existing file unless asked."""
        arrays = dict(positions=np.asarray(self.positions, np.float64), radii=np.asarray(self.radii, np.float64),
                      box=np.asarray(self.box, np.float64), periodic=np.asarray(self.periodic, bool),
                      metadata=np.asarray(json.dumps(self.metadata, sort_keys=True)))
        if self.contacts is not None:
            arrays["contacts"] = np.asarray(self.contacts, np.int64).reshape(-1, 2)
        if self.cluster is not None:
            arrays["cluster"] = np.asarray(self.cluster, np.int64)
        if self.merge_history is not None:
            arrays["merge_history"] = np.asarray(self.merge_history, np.float64).reshape(-1, 2)
        with atomic_file(Path(path), overwrite=overwrite, suffix=".npz") as tmp:
            with open(tmp, "wb") as handle:
                np.savez(handle, **arrays)


def _require(data, name: str, source: str, shape_ok, shape_text: str) -> np.ndarray:
    if name not in data:
        raise InputError(source, name, "is missing from the structure file",
                         f"write '{name}' {shape_text} into the .npz (see the structure file format in the README)")
    array = np.asarray(data[name], dtype=np.float64)
    if not shape_ok(array.shape):
        raise InputError(source, name, f"has shape {array.shape}, expected {shape_text}", "fix the array's shape")
    if not np.all(np.isfinite(array)):
        raise InputError(source, name, "holds NaN or infinite values", "write finite values in metres")
    return array


def load_structure(path: Path) -> Structure:
    """Read a structure ``.npz``, checking every array (shape, finiteness, positive radii)."""
    path = Path(path)
    source = str(path)
    if not path.is_file():
        raise InputError(source, None, "structure file not found", "check the path")
    try:
        data = np.load(path, allow_pickle=False)
    except Exception as error:  # numpy raises several types for a bad archive
        raise InputError(source, None, f"is not a readable .npz file ({error})", "give a file written by numpy.savez") from error
    with data:
        positions = _require(data, "positions", source, lambda s: len(s) == 2 and s[1] == 3, "(N,3) [m]")
        n = positions.shape[0]
        radii = _require(data, "radii", source, lambda s: s == (n,), f"({n},) [m]")
        box = _require(data, "box", source, lambda s: s == (3,), "(3,) [m]")
        if np.any(radii <= 0):
            raise InputError(source, "radii", f"holds {int(np.sum(radii <= 0))} non-positive radii", "every radius must be > 0 m")
        if np.any(box <= 0):
            raise InputError(source, "box", "has a non-positive edge", "every box edge must be > 0 m")
        contacts = None
        if "contacts" in data:
            contacts = np.asarray(data["contacts"], dtype=np.int64).reshape(-1, 2)
            if contacts.size and (contacts.min() < 0 or contacts.max() >= n):
                raise InputError(source, "contacts", "refers to particles that do not exist", f"indices must lie in 0..{n - 1}")
        cluster = np.asarray(data["cluster"], dtype=np.int64) if "cluster" in data else None
        periodic = tuple(bool(p) for p in data["periodic"]) if "periodic" in data else (False, False, False)
        metadata = json.loads(str(data["metadata"])) if "metadata" in data else {}
        history = np.asarray(data["merge_history"], np.float64).reshape(-1, 2) if "merge_history" in data else None
    return Structure(positions, radii, box, contacts, cluster, periodic, metadata, history)
