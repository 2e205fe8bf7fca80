"""The run loop: drives the solver through a protocol, logs the curve, tracks bond breaks and
detachments, and feeds frames and events to the recorders (which it never imports)."""

from __future__ import annotations

import dataclasses
import sys
import time
from typing import Sequence

import numpy as np
from ..warp_setup import wp

from ..dem.kernels import C_BROKEN, C_CONTACTS, C_SHEAR_BROKEN, P_Z_BOTTOM, P_Z_TOP
from ..dem.laws import MODE_NAMES
from ..dem.solver import Solver
from ..dem.specimen import bond_components
from ..errors import InputError
from ..record.base import DETACHED, BondBreak, Detachment, Frame, Recorder
from ..structure.surface import specific_surface_area
from .compression import StrainPath

CURVE_COLUMNS = ("step", "time_s", "strain", "stress_pa", "stress_bottom_pa", "stress_top_pa", "intact_bonds",
                 "broken_bonds", "broken_bond_fraction", "shear_broken_bond_fraction", "contacts", "kinetic_energy_j",
                 "lateral_strain", "platen_gap_m", "specific_surface_area_m2_per_kg")
BLOW_UP_MOVE = 0.5     # a ball moving more than this fraction of its radius in one step means the run is unstable


@dataclasses.dataclass
class RunOutput:
    """What the loop produced: the curve table, the event rows, and loop statistics."""

    curve: dict
    events: list
    steps: int
    seconds: float
    neighbour_builds: int
    final_frame: Frame | None = None


class EventTracker:
    """Turns the device's break records into BondBreak events, and finds detachments: groups of
    particles that lost their last bond path to the main (largest initial) component."""

    def __init__(self, solver: Solver):
        spec = solver.model.specimen
        self.solver = solver
        self.n = spec.n
        self.bonds = spec.bonds
        self.main0 = spec.main_component
        self.state = spec.initial_state.copy()
        self.reported = np.zeros(len(spec.bonds), bool)
        self.intact = np.ones(len(spec.bonds), bool)
        self.detached = np.zeros(spec.n, bool)
        self.broken = 0

    def poll(self, source: str, strain_now: float | None = None) -> tuple[list, list]:
        """New events since the last poll (host copies only when the break counter moved). ``strain_now``
        [1], where given, is the strain of the new breaks (the kernel's platen strain is not the protocol's)."""
        count = int(self.solver.counters()[C_BROKEN])
        if count == self.broken:
            return [], []
        self.broken = count
        s = self.solver.state
        mode = s.bond_mode.numpy()[:len(self.bonds)]
        fresh = np.nonzero((mode != 0) & ~self.reported)[0]
        step = s.break_step.numpy()[fresh]
        strain = s.break_strain.numpy()[fresh] if strain_now is None else np.full(len(fresh), strain_now)
        position = s.break_position.numpy()[fresh]
        order = np.lexsort((fresh, step))
        breaks = [BondBreak(step=int(step[k]), strain=float(strain[k]), i=int(self.bonds[fresh[k], 0]),
                            j=int(self.bonds[fresh[k], 1]), mode=MODE_NAMES[int(mode[fresh[k]])],
                            position_m=tuple(float(c) for c in position[k])) for k in order]
        self.reported[fresh] = True
        self.intact[fresh] = False
        return breaks, self._detachments(breaks, source)

    def _detachments(self, breaks: list, source: str) -> list:
        labels = bond_components(self.n, self.bonds[self.intact])
        candidates = self.main0 & ~self.detached
        if not candidates.any():
            return []
        main_label = int(np.argmax(np.bincount(labels[candidates], minlength=labels.max() + 1)))
        lost = candidates & (labels != main_label)
        out = []
        last = breaks[-1]
        x = self.solver.state.x.numpy()
        for label in np.unique(labels[lost]):
            group = np.nonzero((labels == label) & lost)[0]
            centre = x[group].mean(axis=0)
            out.append(Detachment(step=last.step, strain=last.strain, particles=tuple(int(g) for g in group),
                                  size=int(group.size), position_m=tuple(float(c) for c in centre)))
        self.detached[lost] = True
        self.state[lost] = DETACHED
        return out


def _event_rows(breaks, detachments) -> list[dict]:
    rows = [dict(kind="bond_break", step=b.step, strain=b.strain, i=b.i, j=b.j, mode=b.mode, x_m=b.position_m[0],
                 y_m=b.position_m[1], z_m=b.position_m[2]) for b in breaks]
    rows += [dict(kind="detachment", step=d.step, strain=d.strain, i=d.particles[0], x_m=d.position_m[0],
                  y_m=d.position_m[1], z_m=d.position_m[2], size=d.size) for d in detachments]
    return rows


@dataclasses.dataclass(frozen=True)
class SurfaceAreaMeter:
    """Measures the specimen's specific surface area [m^2/kg] (:func:`aerowarp.structure.surface.specific_surface_area`:
    every particle at the skeletal density [kg/m^3], probed by a gas molecule of ``probe_radius_m`` [m]) on every
    ``every``-th logged row and at the turning points and the end; the other rows hold NaN."""

    skeletal_density_kg_m3: float
    probe_radius_m: float
    every: int

    def measure(self, solver: Solver) -> float:
        spec = solver.model.specimen
        periodic = (spec.periodic_xy, spec.periodic_xy, False)
        return specific_surface_area(solver.state.x.numpy(), spec.radii, self.skeletal_density_kg_m3, self.probe_radius_m,
                                     box=spec.box, periodic=periodic)


class CurveLogger:
    """Computes one row of the logged table (the same row goes to curve.csv and to frames)."""

    def __init__(self, solver: Solver, protocol: StrainPath, surface: SurfaceAreaMeter | None = None):
        self.solver = solver
        self.protocol = protocol
        self.surface = surface
        model = solver.model
        spec = model.specimen
        self.bonds0 = len(spec.bonds)
        mask = spec.main_component if spec.main_component.any() else np.ones(spec.n, bool)
        self.mask = wp.array(mask.astype(np.int32), dtype=wp.int32, device=model.device)
        self.periodic = spec.periodic_xy
        self.rg0 = None
        self.rows: dict[str, list] = {c: [] for c in CURVE_COLUMNS}

    def row(self, step: int) -> dict:
        solver = self.solver
        counters = solver.counters()
        obs = solver.observe(self.mask)
        c, sx, sy, sxx = obs[2], obs[3], obs[4], obs[5]
        rg = np.sqrt(max(sxx / c - (sx / c) ** 2 - (sy / c) ** 2, 0.0)) if c > 0 else np.nan
        if self.rg0 is None:
            self.rg0 = rg
        broken = int(counters[C_BROKEN])
        return {"step": step, "time_s": step * solver.model.dt, **self.protocol.measure(solver),
                "intact_bonds": self.bonds0 - broken, "broken_bonds": broken,
                "broken_bond_fraction": broken / self.bonds0 if self.bonds0 else 0.0,
                "shear_broken_bond_fraction": int(counters[C_SHEAR_BROKEN]) / self.bonds0 if self.bonds0 else 0.0,
                "contacts": int(counters[C_CONTACTS]),
                "kinetic_energy_j": obs[0] + obs[1],
                "lateral_strain": rg / self.rg0 - 1.0 if self.protocol.lateral_strain and not self.periodic else np.nan,
                "_max_move": obs[6], "_non_finite": obs[7]}

    def log(self, row: dict, milestone: bool = False) -> None:
        """Append ``row``; the surface area is measured on schedule, and always at a ``milestone`` (a turn, the end)."""
        if self.rows["step"] and self.rows["step"][-1] == row["step"]:
            return
        measured = self.surface is not None and (milestone or len(self.rows["step"]) % self.surface.every == 0)
        row["specific_surface_area_m2_per_kg"] = self.surface.measure(self.solver) if measured else np.nan
        for c in CURVE_COLUMNS:
            self.rows[c].append(row[c])

    def curve(self) -> dict:
        return {c: np.asarray(v, dtype=np.float64) for c, v in self.rows.items()}


def _check_stable(row: dict, source: str, model) -> None:
    if row["_non_finite"] > 0 or not np.isfinite(row["kinetic_energy_j"]) or row["_max_move"] > BLOW_UP_MOVE:
        raise InputError(source, "material.dt_safety",
                         f"the run blew up at step {row['step']} (strain {row['strain']:.4f}): "
                         f"a ball moved {row['_max_move']:.3g} of its radius in one step, kinetic energy "
                         f"{row['kinetic_energy_j']:.3g} J (dt = {model.dt:.3g} s, safety {model.material.dt_safety})",
                         "lower material.dt_safety (e.g. 0.25) or timestep_s, lower the platen speed, "
                         "or check for extreme stiffness values (kn, bond_kn, contact_stiffening)")


def make_frame(solver: Solver, tracker: EventTracker, row: dict) -> Frame:
    """A host copy of the particle and bond state for the recorders."""
    s, spec = solver.state, solver.model.specimen
    intact = tracker.intact
    ratio = s.bond_ratio.numpy()[:len(spec.bonds)][intact] if len(spec.bonds) else np.zeros(0)
    platen = s.platen.numpy()
    box = spec.box.copy()
    return Frame(step=int(row["step"]), time_s=float(row["time_s"]), strain=float(row["strain"]),
                 positions_m=np.array(s.x.numpy(), copy=True), radii_m=spec.radii, particle_state=tracker.state.copy(),
                 bonds=spec.bonds[intact], bond_stress_ratio=np.array(ratio, copy=True),
                 platens_z_m=(float(platen[P_Z_BOTTOM]), float(platen[P_Z_TOP])), box_m=box,
                 scalars={k: float(v) for k, v in row.items() if not k.startswith("_")},
                 rollers_m=solver.rollers.read()[:, :3] if s.roller_count else None)


def run_protocol(solver: Solver, protocol: StrainPath, recorders: Sequence[Recorder] = (), progress: bool = False,
                 log_rows: int = 1000, max_steps: int = 50_000_000, source: str = "scene",
                 surface: SurfaceAreaMeter | None = None) -> RunOutput:
    """Run ``protocol`` to its end. Returns the curve, the events and the loop's timing.

    The curve is logged about ``log_rows`` times, plus at every protocol turning point; frames go to
    each recorder when its trigger asks; events go to every recorder on the step they are found;
    ``surface`` (optional) measures the specific surface area on some of the logged rows."""
    from tqdm import tqdm

    model = solver.model
    spec = model.specimen
    logger = CurveLogger(solver, protocol, surface)
    tracker = EventTracker(solver)
    strain = 0.0
    protocol.start(solver, strain)
    expected = int(np.ceil(protocol.steps_left(strain, model.dt)))
    if expected > max_steps:
        raise InputError(source, "protocol.max_steps",
                         f"the protocol needs about {expected} steps, more than max_steps = {max_steps}",
                         "raise protocol.max_steps, or load faster (platen_speed_m_s / platen_step_m)")
    log_every = max(1, expected // max(1, log_rows))
    events: list[dict] = []
    first = logger.row(0)
    logger.log(first)
    initial = make_frame(solver, tracker, first)
    for recorder in recorders:
        recorder.wants_frame(0, 0.0)
        recorder.start(initial)
    bar = tqdm(total=expected, disable=not progress, file=sys.stderr, unit="step", dynamic_ncols=True,
               desc=f"{protocol.verb} {spec.n} balls")
    step = 0
    done = False
    started = time.perf_counter()
    last_bar = 0
    while not done:
        increment = protocol.strain_increment(model.dt)
        solver.step()
        step += 1
        strain += increment
        done = protocol.update(strain)
        breaks, detachments = tracker.poll(source, None if protocol.kernel_strain else strain)
        if breaks:
            events.extend(_event_rows(breaks, detachments))
            for recorder in recorders:
                recorder.events(step, strain, breaks, detachments)
        wanted = [r for r in recorders if r.wants_frame(step, strain)]
        log_now = step % log_every == 0 or protocol.turned or done
        if log_now or wanted:  # a frame reads the same row, but never adds one to curve.csv
            row = logger.row(step)
            _check_stable(row, source, model)
            if log_now:
                logger.log(row, milestone=protocol.turned or done)
            if wanted:
                frame = make_frame(solver, tracker, row)
                for recorder in wanted:
                    recorder.frame(frame)
        if step - last_bar >= 1000:
            bar.update(step - last_bar)
            last_bar = step
        if step >= max_steps:
            raise InputError(source, "protocol.max_steps", f"the run reached max_steps = {max_steps} before its end",
                             "raise protocol.max_steps, or load faster")
    seconds = time.perf_counter() - started
    bar.update(step - last_bar)
    bar.close()
    final = logger.row(step)
    logger.log(final, milestone=True)
    return RunOutput(curve=logger.curve(), events=events, steps=step, seconds=seconds,
                     neighbour_builds=solver.verlet.builds, final_frame=make_frame(solver, tracker, final))
