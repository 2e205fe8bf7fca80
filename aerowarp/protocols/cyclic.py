"""Cyclic loading and unloading through a list of strain targets (thesis Fig. 17)."""

from __future__ import annotations

from .compression import StrainPath


class CyclicCompression(StrainPath):
    """Load and unload through ``strains`` [1] in order (e.g. 0.02, 0, 0.1, 0.02, 0.3) at
    ``speed_m_s`` per platen. On unloading the platens move apart at the same speed; once the
    specimen's permanent set is reached it loses the platens and the stress is zero."""

    def __init__(self, strains, speed_m_s: float, ramp_steps: int = 0):
        super().__init__(strains, speed_m_s, ramp_steps)
