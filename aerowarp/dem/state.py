"""The State: the warp arrays that change each step (particles, bonds, platens, counters)."""

from __future__ import annotations

import dataclasses

import numpy as np
from ..warp_setup import wp

from .kernels import COUNTER_SLOTS, P_Z_BOTTOM, P_Z_TOP, PLATEN_SLOTS, R_RADIUS, R_X, R_Z, ROLLER_SLOTS
from .model import Model


vec3d = wp.vec3d


@dataclasses.dataclass
class State:
    """Per particle: ``x`` [m], ``v`` [m/s], ``w`` [rad/s], ``force`` [N], ``moment`` [N m] (vec3d).

    Per bond (persistent until it breaks): end indices ``bond_a``, ``bond_b``; ``bond_dref`` [m]
    stress-free centre distance; ``bond_fs`` [N], ``bond_mt``, ``bond_mb`` [N m] shear force and
    twisting/bending moments on B; ``bond_plastic`` [1] accumulated plastic deformation of a yielding bond in
    units of its brittle failure deformation (``laws.ductile_failure``); ``bond_mode`` (0 intact, 1 tension, 2 shear); ``pair_fs`` [N],
    ``pair_mr`` [N m] the pair's contact history; ``bond_ratio`` [1] max(sigma/sigma_c, tau/tau_c);
    ``break_step``, ``break_strain`` [1], ``break_position`` [m].
    Platens: ``platen`` (see ``kernels.P_*``) and ``wall_fs_bottom/top`` [N] per ball; rollers (three-point
    bending): ``roller`` (``kernels.R_*`` per roller) and ``roller_count`` (0: the platens load the specimen);
    ``counters`` (step, broken bonds, of them broken in shear, contacts, rebuild flag).
    """

    x: wp.array
    v: wp.array
    w: wp.array
    force: wp.array
    moment: wp.array
    bond_a: wp.array
    bond_b: wp.array
    bond_radius: wp.array
    bond_dref: wp.array
    bond_mode: wp.array
    bond_fs: wp.array
    bond_mt: wp.array
    bond_mb: wp.array
    bond_plastic: wp.array
    pair_fs: wp.array
    pair_mr: wp.array
    bond_ratio: wp.array
    break_step: wp.array
    break_strain: wp.array
    break_position: wp.array
    wall_fs_bottom: wp.array
    wall_fs_top: wp.array
    platen: wp.array
    counters: wp.array
    roller: wp.array
    roller_count: int = 0

    @classmethod
    def from_model(cls, model: Model, velocities: np.ndarray | None = None, rollers: np.ndarray | None = None) -> "State":
        """The initial state: particles at rest (or at ``velocities`` [m/s]), bonds stress-free; ``rollers``
        (k, 3): centre x, z and radius [m] of rollers at rest (three-point bending), else none."""
        device = model.device
        spec = model.specimen
        n, b = spec.n, len(spec.bonds)
        nb = max(b, 1)

        def vec(values=None, size=n):
            if values is None:
                return wp.zeros(max(size, 1), dtype=vec3d, device=device)
            return wp.array(np.asarray(values, np.float64).reshape(-1, 3), dtype=vec3d, device=device)

        def ints(values, size):
            out = np.zeros(max(size, 1), np.int32)
            out[:len(values)] = values
            return wp.array(out, dtype=wp.int32, device=device)

        def floats(values, size):
            out = np.zeros(max(size, 1), np.float64)
            out[:len(values)] = values
            return wp.array(out, dtype=wp.float64, device=device)

        platen = np.zeros(PLATEN_SLOTS)
        platen[P_Z_BOTTOM], platen[P_Z_TOP] = spec.platens_z
        rollers = np.zeros((0, 3)) if rollers is None else np.asarray(rollers, np.float64).reshape(-1, 3)
        roller = np.zeros((max(len(rollers), 1), ROLLER_SLOTS))
        roller[:len(rollers), [R_X, R_Z, R_RADIUS]] = rollers
        return cls(x=vec(spec.positions), v=vec(velocities), w=vec(), force=vec(), moment=vec(),
                   bond_a=ints(spec.bonds[:, 0], b), bond_b=ints(spec.bonds[:, 1], b),
                   bond_radius=floats(model.bond_radius_np, b), bond_dref=floats(spec.bond_distance, b),
                   bond_mode=ints([], b), bond_fs=vec(size=nb), bond_mt=vec(size=nb), bond_mb=vec(size=nb),
                   bond_plastic=floats([], b),
                   pair_fs=vec(size=nb), pair_mr=vec(size=nb), bond_ratio=floats([], b), break_step=ints([], b),
                   break_strain=floats([], b), break_position=vec(size=nb), wall_fs_bottom=vec(), wall_fs_top=vec(),
                   platen=wp.array(platen, dtype=wp.float64, device=device),
                   counters=wp.zeros(COUNTER_SLOTS, dtype=wp.int32, device=device),
                   roller=wp.array(roller.reshape(-1), dtype=wp.float64, device=device), roller_count=len(rollers))
