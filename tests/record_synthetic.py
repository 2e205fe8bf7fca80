"""A synthetic run for the recorder tests: a small bonded lattice squeezed between platens whose
bonds break at known strains. It drives recorders exactly as the run loop does (start, frame on
the trigger, events on every step that has them, finish), so the recorders are tested without the
DEM. Geometry in SI: particles of radius 2 nm on a 4 nm lattice."""

from __future__ import annotations

import itertools

import numpy as np

from aerowarp.record.base import BACKBONE, DEAD_END, DETACHED, BondBreak, Detachment, Frame

RADIUS_M = 2e-9
SPACING_M = 4e-9


def lattice(nx: int = 5, ny: int = 5, nz: int = 8):
    """Particle positions (N,3) [m] on a cubic lattice and its nearest-neighbour bonds (B,2)."""
    index = {}
    points = []
    for k, (i, j, l) in enumerate(itertools.product(range(nx), range(ny), range(nz))):
        index[(i, j, l)] = k
        points.append(((i + 0.5) * SPACING_M, (j + 0.5) * SPACING_M, (l + 0.5) * SPACING_M))
    bonds = []
    for (i, j, l), k in index.items():
        for d in ((1, 0, 0), (0, 1, 0), (0, 0, 1)):
            other = index.get((i + d[0], j + d[1], l + d[2]))
            if other is not None:
                bonds.append((k, other))
    return np.array(points), np.array(bonds, dtype=np.int64), np.array([nx, ny, nz]) * SPACING_M


class SyntheticRun:
    """Compress the lattice affinely to ``final_strain`` [1] over ``steps``; bond b breaks at the
    strain ``break_strain[b]`` (uniform random, seeded), in tension if it is vertical, else in shear.
    ``curve`` and ``events`` are what a result folder would hold."""

    def __init__(self, steps: int = 200, final_strain: float = 0.8, seed: int = 0, shape=(5, 5, 8)):
        self.steps = steps
        self.final_strain = final_strain
        self.positions0, self.bonds, self.box = lattice(*shape)
        rng = np.random.default_rng(seed)
        self.break_strain = rng.uniform(0.05, 1.1 * final_strain, len(self.bonds))
        self.radii = np.full(len(self.positions0), RADIUS_M)
        self.curve: dict[str, list] = {k: [] for k in ("step", "time_s", "strain", "stress_pa", "intact_bonds",
                                                         "contacts", "kinetic_energy_j")}
        self.events: list[dict] = []

    def strain(self, step: int) -> float:
        return self.final_strain * step / self.steps

    def frame(self, step: int, intact: np.ndarray, detached: np.ndarray) -> Frame:
        strain = self.strain(step)
        positions = self.positions0.copy()
        positions[:, 2] *= 1.0 - strain
        bonds = self.bonds[intact]
        degree = np.bincount(bonds.ravel(), minlength=len(positions))
        state = np.where(degree == 1, DEAD_END, BACKBONE).astype(np.int8)
        state[detached] = DETACHED
        ratio = strain / self.break_strain[intact]
        stress = 1e6 * strain * intact.mean()
        scalars = {"strain": strain, "stress_pa": stress, "intact_bonds": float(intact.sum()),
                   "contacts": float(intact.sum()), "kinetic_energy_j": 1e-20 * strain}
        return Frame(step=step, time_s=step * 1e-12, strain=strain, positions_m=positions, radii_m=self.radii,
                     particle_state=state, bonds=bonds, bond_stress_ratio=ratio,
                     platens_z_m=(0.0, self.box[2] * (1.0 - strain)), box_m=self.box, scalars=scalars)

    def drive(self, recorders) -> "SyntheticRun":
        intact = np.ones(len(self.bonds), bool)
        detached = np.zeros(len(self.positions0), bool)
        first = self.frame(0, intact, detached)
        for r in recorders:
            r.start(first)
        for step in range(1, self.steps + 1):
            strain = self.strain(step)
            newly = intact & (self.break_strain <= strain)
            intact &= ~newly
            frame = None
            breaks = []
            for b in np.flatnonzero(newly):
                i, j = (int(v) for v in self.bonds[b])
                vertical = self.positions0[i, 2] != self.positions0[j, 2]
                centre = tuple(0.5 * (self.positions0[i] + self.positions0[j]) * (1, 1, 1 - strain))
                breaks.append(BondBreak(step, strain, i, j, "tension" if vertical else "shear", centre))
            degree = np.bincount(self.bonds[intact].ravel(), minlength=len(detached))
            lost = np.flatnonzero((degree == 0) & ~detached)
            detached[lost] = True
            detachments = [Detachment(step, strain, (int(p),), 1, tuple(self.positions0[p] * (1, 1, 1 - strain)))
                           for p in lost]
            for b in breaks:
                self.events.append({"kind": "bond_break", "step": step, "strain": strain, "i": b.i, "j": b.j,
                                    "mode": b.mode, "x_m": b.position_m[0], "y_m": b.position_m[1],
                                    "z_m": b.position_m[2]})
            for d in detachments:
                self.events.append({"kind": "detachment", "step": step, "strain": strain, "size": d.size,
                                    "x_m": d.position_m[0], "y_m": d.position_m[1], "z_m": d.position_m[2]})
            if breaks or detachments:
                for r in recorders:
                    r.events(step, strain, breaks, detachments)
            for r in recorders:
                if r.wants_frame(step, strain):
                    frame = frame or self.frame(step, intact, detached)
                    r.frame(frame)
            row = self.frame(step, intact, detached)
            for k in self.curve:
                self.curve[k].append(row.step if k == "step" else row.time_s if k == "time_s" else row.scalars[k])
        last = self.frame(self.steps, intact, detached)
        for r in recorders:
            r.finish(last, {"bonds_broken": int((~intact).sum()), "final_strain": self.final_strain})
        return self

    def result(self):
        from aerowarp.result import Result

        return Result({k: np.asarray(v, float) for k, v in self.curve.items()}, self.events,
                      {"modulus_pa": 1e6, "strength_pa": float(max(self.curve["stress_pa"]))})
