"""Uniaxial compression: both platens close at a constant speed through strain targets."""

from __future__ import annotations

import math

from ..dem.kernels import P_F_BOTTOM, P_F_TOP, P_Z_BOTTOM, P_Z_TOP


class StrainPath:
    """Drive the loading fixture through strain targets at a constant speed [m/s].

    Loading (target above the current strain) closes the gap, unloading opens it. The speed ramps up
    linearly over the first ``ramp_steps`` steps, so that the fixture does not hit the specimen. ``update`` is
    called every step with the current nominal strain [1] and returns True when the last target is
    reached. ``turned`` is True on the step a target was reached (the loop logs a row there).

    This class drives the two platens of a compression test, each at ``speed_m_s``: the nominal strain
    is the platen gap's change over its initial value. Subclasses (three-point bending) drive another
    fixture through :meth:`_drive` and measure it in :meth:`measure`.
    """

    kernel_strain = True
    """The bond kernel's strain (from the platen gap) is this protocol's strain: break events keep it."""
    closing_per_speed = 2.0
    """The fixture's gap closes at this multiple of ``speed`` [1]: both platens move."""
    lateral_strain = True
    """The lateral strain (radius of gyration across the loading axis) is a meaningful observable."""
    verb = "compress"

    def __init__(self, targets, speed_m_s: float, ramp_steps: int = 0):
        self.targets = tuple(float(t) for t in targets)
        self.speed = float(speed_m_s)
        self.ramp_steps = int(ramp_steps)
        self.steps = 0
        self.index = 0
        self.direction = 0
        self.turned = False
        self.gauge_m = math.nan
        self._solver = None

    def start(self, solver, strain: float) -> None:
        self._solver = solver
        self.gauge_m = self.gauge_length(solver)
        self._aim(strain)

    def gauge_length(self, solver) -> float:
        """Closing of the fixture's gap per unit strain [m]: the initial platen gap."""
        return solver.model.specimen.height_m

    def _drive(self, speed_m_s: float) -> None:
        """Move the fixture at ``speed_m_s`` [m/s], loading positive."""
        self._solver.platens.set_velocity(speed_m_s, -speed_m_s)

    def _current_speed(self) -> float:
        if self.steps >= self.ramp_steps:
            return self.speed
        return self.speed * (self.steps + 1) / self.ramp_steps

    def _aim(self, strain: float) -> None:
        self.direction = 1 if self.targets[self.index] > strain else -1
        self._drive(self.direction * self._current_speed())

    def closing_speed(self) -> float:
        """Rate of change of the fixture's gap [m/s], closing positive."""
        return self.closing_per_speed * self.direction * self._current_speed()

    def strain_increment(self, dt_s: float) -> float:
        """The nominal strain [1] this step adds, loading positive."""
        return self.closing_speed() * dt_s / self.gauge_m

    @property
    def loading_strain_rate(self) -> float:
        """The nominal strain rate [1/s] at full speed."""
        return self.closing_per_speed * self.speed / self.gauge_m

    def update(self, strain: float) -> bool:
        self.turned = False
        self.steps += 1
        if self.steps <= self.ramp_steps:
            self._aim(strain)
        target = self.targets[self.index]
        if (strain - target) * self.direction < 0:
            return False
        self.turned = True
        self.index += 1
        if self.index == len(self.targets):
            self._drive(0.0)
            return True
        self._aim(strain)
        return False

    def path_length(self, strain: float) -> float:
        """Total strain [1] still to travel from ``strain`` through the remaining targets."""
        total, current = 0.0, strain
        for target in self.targets[self.index:]:
            total += abs(target - current)
            current = target
        return total

    def steps_left(self, strain: float, dt_s: float) -> float:
        """About how many steps [1] the remaining path takes (the ramp runs at half speed on average)."""
        return self.path_length(strain) * self.gauge_m / (self.closing_per_speed * self.speed * dt_s) + 0.5 * self.ramp_steps

    def measure(self, solver) -> dict:
        """The fixture's logged columns: strain [1], stress_pa (mean of both platens), stress_bottom_pa,
        stress_top_pa [Pa] (compression positive) and platen_gap_m [m]."""
        spec = solver.model.specimen
        platen = solver.state.platen.numpy()
        gap = platen[P_Z_TOP] - platen[P_Z_BOTTOM]
        return {"strain": (spec.height_m - gap) / spec.height_m,
                "stress_pa": 0.5 * (platen[P_F_BOTTOM] + platen[P_F_TOP]) / spec.area_m2,
                "stress_bottom_pa": platen[P_F_BOTTOM] / spec.area_m2, "stress_top_pa": platen[P_F_TOP] / spec.area_m2,
                "platen_gap_m": gap}


class UniaxialCompression(StrainPath):
    """Monotonic compression to ``target_strain`` [1] at ``speed_m_s`` per platen."""

    def __init__(self, target_strain: float, speed_m_s: float, ramp_steps: int = 0):
        super().__init__((target_strain,), speed_m_s, ramp_steps)
