"""Uniaxial compression: both platens close at a constant speed up to a target strain."""

from __future__ import annotations

from ..dem.walls import Platens


class StrainPath:
    """Drive the platens through strain targets at a constant speed [m/s] per platen.

    Loading (target above the current strain) closes the gap, unloading opens it. The speed ramps up
    linearly over the first ``ramp_steps`` steps, so that the platens do not hit the specimen. ``update`` is
    called every step with the current nominal strain [1] and returns True when the last target is
    reached. ``turned`` is True on the step a target was reached (the loop logs a row there).
    """

    def __init__(self, targets, speed_m_s: float, ramp_steps: int = 0):
        self.targets = tuple(float(t) for t in targets)
        self.speed = float(speed_m_s)
        self.ramp_steps = int(ramp_steps)
        self.steps = 0
        self.index = 0
        self.direction = 0
        self.turned = False
        self._platens: Platens | None = None

    def start(self, platens: Platens, strain: float) -> None:
        self._platens = platens
        self._aim(strain)

    def _current_speed(self) -> float:
        if self.steps >= self.ramp_steps:
            return self.speed
        return self.speed * (self.steps + 1) / self.ramp_steps

    def _aim(self, strain: float) -> None:
        self.direction = 1 if self.targets[self.index] > strain else -1
        v = self.direction * self._current_speed()
        self._platens.set_velocity(v, -v)

    def closing_speed(self) -> float:
        """Rate of change of the platen gap [m/s], closing positive."""
        return 2.0 * self.direction * self._current_speed()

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
            self._platens.set_velocity(0.0, 0.0)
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


class UniaxialCompression(StrainPath):
    """Monotonic compression to ``target_strain`` [1] at ``speed_m_s`` per platen."""

    def __init__(self, target_strain: float, speed_m_s: float, ramp_steps: int = 0):
        super().__init__((target_strain,), speed_m_s, ramp_steps)
