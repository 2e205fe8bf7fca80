"""What a run shows its observers: frames, events, and the recorder interface.

This module is plain Python and numpy so that the DEM and the protocols can emit frames and
events without importing rerun, pyvista or VTK. Concrete recorders live beside it.
"""

from __future__ import annotations

import dataclasses
from typing import Mapping, Sequence

import numpy as np

# Particle states, as used in frames and colours.
BACKBONE = 0   # bonded, on the 2-edge-connected load-bearing backbone
DEAD_END = 1   # bonded, but on a dead end (structure analysis)
DETACHED = 2   # had bonds at the start and has lost its last one
UNBONDED = 3   # never had a bond
PARTICLE_STATE_NAMES = ("backbone", "dead_end", "detached", "unbonded")


@dataclasses.dataclass(frozen=True)
class BondBreak:
    """A parallel bond that failed. ``position_m`` is the bond centre [m]; ``mode`` is
    ``"tension"`` or ``"shear"``; ``strain`` is the nominal specimen strain [1] at the break."""

    step: int
    strain: float
    i: int
    j: int
    mode: str
    position_m: tuple[float, float, float]


@dataclasses.dataclass(frozen=True)
class Detachment:
    """Particles that lost their last bond path to the backbone at ``step`` (logged once).

    ``particles`` are the ids of the detached group; ``size`` its particle count."""

    step: int
    strain: float
    particles: tuple[int, ...]
    size: int
    position_m: tuple[float, float, float]


@dataclasses.dataclass(frozen=True)
class Frame:
    """A snapshot of the run, copied to the host.

    positions_m (N,3) [m], radii_m (N,) [m], particle_state (N,) int8 (BACKBONE..UNBONDED),
    bonds (B,2) intact bond pairs, bond_stress_ratio (B,) [1] max(sigma/sigma_c, tau/tau_c),
    platens_z_m (bottom, top) [m], box_m (3,) [m] lateral extent for drawing, and ``scalars``:
    the logged quantities of this step (stress_pa, strain, intact_bonds, contacts,
    kinetic_energy_j, ...), the same row that goes into ``curve.csv``. In three-point bending the
    rollers load the specimen instead of the platens: ``rollers_m`` (k,3) centre x, z and radius [m].
    """

    step: int
    time_s: float
    strain: float
    positions_m: np.ndarray
    radii_m: np.ndarray
    particle_state: np.ndarray
    bonds: np.ndarray
    bond_stress_ratio: np.ndarray
    platens_z_m: tuple[float, float]
    box_m: np.ndarray
    scalars: Mapping[str, float]
    rollers_m: np.ndarray | None = None


class Recorder:
    """Observer interface. A run calls ``start`` once, ``frame`` when ``wants_frame`` says so,
    ``events`` whenever bonds break or particles detach, and ``finish`` at the end.

    ``every_steps`` [steps] and ``at_strains`` [1] form the trigger; ``at_strains`` frames are
    taken at the first step whose strain reaches each value.
    """

    def __init__(self, every_steps: int = 0, at_strains: Sequence[float] = ()):
        self.every_steps = int(every_steps)
        self.at_strains = tuple(sorted(float(s) for s in at_strains))
        self._next_strain = 0

    def wants_frame(self, step: int, strain: float) -> bool:
        wanted = self.every_steps > 0 and step % self.every_steps == 0
        while self._next_strain < len(self.at_strains) and strain >= self.at_strains[self._next_strain]:
            self._next_strain += 1
            wanted = True
        return wanted

    def start(self, frame: Frame) -> None:
        """Called once with the initial frame."""

    def frame(self, frame: Frame) -> None:
        """Called on each triggered frame."""

    def events(self, step: int, strain: float, breaks: Sequence[BondBreak], detachments: Sequence[Detachment]) -> None:
        """Called on every step that has events; events are never subsampled."""

    def finish(self, frame: Frame, summary: Mapping) -> None:
        """Called once with the final frame and the run's summary."""


class NullRecorder(Recorder):
    """Records nothing; the reference against which recorders are shown to change no physics."""
