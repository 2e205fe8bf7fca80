"""The Solver: one step = platens (and rollers), bonds, contacts, platen (or roller) contacts, integration
(recorded launches)."""

from __future__ import annotations

import numpy as np
from ..warp_setup import wp

from . import kernels as K
from .model import Model
from .neighbours import VerletList
from .state import State
from .walls import Platens, Rollers



class Solver:
    """Advances a :class:`State` of a :class:`Model` in place, one explicit step at a time.

    The kernels of a step are recorded launches (``wp.launch(..., record_cmd=True)``), which
    costs ~1.5-3 us per launch instead of ~15-20 us. The Verlet list is rebuilt (and the contact
    launch re-recorded) when the integrator flags a move of more than half the skin.
    """

    def __init__(self, model: Model, state: State):
        self.model = model
        self.state = state
        self.platens = Platens(state)
        self.rollers = Rollers(state)
        self.device = model.device
        self._cpu = wp.get_device(self.device).is_cpu
        spec = model.specimen
        self.verlet = VerletList(spec.n, spec.radii, spec.bonds, model.skin_m, spec.box, spec.periodic_xy, self.device)
        self._counters = state.counters.numpy() if self._cpu else None
        self.steps = 0
        self._record_fixed()
        self.rebuild()

    def _launch(self, kernel, dim, inputs):
        return wp.launch(kernel, dim=dim, inputs=inputs, device=self.device, record_cmd=True)

    def _record_fixed(self) -> None:
        m, s, p = self.model, self.state, self.model.params
        n, b = m.n, len(m.specimen.bonds)
        self._move = self._launch(K.move_platens, 1, [s.platen, s.counters, p])
        self._bonds = None
        if b:
            self._bonds = self._launch(K.eval_bonds, b, [
                s.bond_a, s.bond_b, s.bond_radius, s.bond_dref, s.bond_mode, s.bond_fs, s.bond_mt, s.bond_mb, s.bond_plastic, s.pair_fs,
                s.pair_mr, s.bond_ratio, s.break_step, s.break_strain, s.break_position, s.x, s.v, s.w, m.radius,
                s.force, s.moment, s.platen, s.counters, p])
        if s.roller_count:
            self._move_rollers = self._launch(K.move_rollers, s.roller_count, [s.roller, p])
            self._walls = self._launch(K.eval_rollers, n, [s.x, m.radius, s.force, s.roller, s.roller_count, p])
        else:
            self._move_rollers = None
            self._walls = self._launch(K.eval_platens, n, [s.x, s.v, s.w, m.radius, s.wall_fs_bottom, s.wall_fs_top,
                                                           s.force, s.moment, s.platen, p])
        self._integrate = None

    def rebuild(self) -> None:
        """Rebuild the Verlet list now and re-record the launches that read it."""
        m, s, p, v = self.model, self.state, self.model.params, self.verlet
        v.build(s.x, m.radius, p)
        self._contacts = self._launch(K.eval_contacts, m.n, [v.neighbours, v.count, v.capacity, v.fs, v.mr, s.x, s.v, s.w,
                                                             m.radius, s.force, s.moment, s.counters, p])
        if self._integrate is None:
            self._integrate = self._launch(K.integrate, m.n, [s.x, s.v, s.w, s.force, s.moment, m.inv_mass, m.inv_inertia,
                                                              v.x_built, s.counters, p])
        self._sequence = [c for c in (self._move, self._move_rollers, self._bonds, self._contacts, self._walls, self._integrate)
                          if c is not None]
        self._clear_flag()

    def _clear_flag(self) -> None:
        if self._cpu:
            self._counters[K.C_REBUILD] = 0
        else:
            host = self.state.counters.numpy()
            host[K.C_REBUILD] = 0
            self.state.counters.assign(host)

    def counters(self) -> np.ndarray:
        """(step, broken bonds, contacts this step, rebuild flag): a view on the CPU, a copy elsewhere."""
        return self._counters if self._cpu else self.state.counters.numpy()

    def step(self) -> None:
        """Advance one time step ``model.dt`` [s]."""
        for command in self._sequence:
            command.launch()
        self.steps += 1
        if self.counters()[K.C_REBUILD]:
            self.rebuild()

    def run(self, steps: int) -> None:
        """Advance ``steps`` time steps."""
        for _ in range(int(steps)):
            self.step()

    def observe(self, lateral_mask: wp.array) -> np.ndarray:
        """Logged sums (see ``kernels.observe``): KE_trans, KE_rot [J], count, sum x, sum y, sum x^2+y^2
        of the masked balls [m, m^2], max |v| dt / R [1], non-finite positions [1]."""
        out = wp.zeros(8, dtype=wp.float64, device=self.device)
        m, s = self.model, self.state
        wp.launch(K.observe, dim=m.n, inputs=[s.x, s.v, s.w, m.mass, m.inertia, m.radius, lateral_mask, out, m.params],
                  device=self.device)
        return out.numpy()
