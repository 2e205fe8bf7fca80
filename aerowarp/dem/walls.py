"""The loading fixtures, host side: the two rigid planar platens (velocity or servo control) and the
rollers of a three-point bend (supports and loading nose), with their forces.

The ball-platen contact law is ``kernels.platen_contact`` (linear, ball and platen stiffness in
series, Coulomb friction), the ball-roller law ``kernels.eval_rollers`` (linear, frictionless); the
motion is applied on the device by ``kernels.move_platens`` and ``kernels.move_rollers``.
"""

from __future__ import annotations

import numpy as np

from .kernels import (P_F_BOTTOM, P_F_TOP, P_SERVO_FORCE, P_SERVO_GAIN, P_SERVO_ON, P_SERVO_VMAX, P_V_BOTTOM, P_V_TOP,
                      P_Z_BOTTOM, P_Z_TOP, R_FX, R_FZ, R_RADIUS, R_VZ, R_X, R_Z, ROLLER_SLOTS)
from .state import State


class Platens:
    """Host access to the platen array of a :class:`State` (one small copy per call off the CPU)."""

    def __init__(self, state: State):
        self.state = state
        self._cpu = state.platen.device.is_cpu

    def _edit(self, values: dict) -> None:
        host = self.state.platen.numpy()
        for slot, value in values.items():
            host[slot] = value
        if not self._cpu:
            self.state.platen.assign(host)

    def set_velocity(self, bottom_m_s: float, top_m_s: float) -> None:
        """Drive the platens at given z velocities [m/s] (bottom +, top - closes the gap)."""
        self._edit({P_SERVO_ON: 0.0, P_V_BOTTOM: float(bottom_m_s), P_V_TOP: float(top_m_s)})

    def set_servo(self, force_n: float, gain_m_per_s_per_n: float, max_speed_m_s: float) -> None:
        """Servo both platens symmetrically to a mean compressive force target [N]:
        closing speed = gain*(target - measured), clamped to max_speed [m/s]."""
        self._edit({P_SERVO_ON: 1.0, P_SERVO_FORCE: float(force_n), P_SERVO_GAIN: float(gain_m_per_s_per_n),
                    P_SERVO_VMAX: float(max_speed_m_s)})

    def read(self) -> dict:
        """Platen positions [m], velocities [m/s] and this step's compressive forces [N]."""
        host = np.array(self.state.platen.numpy(), copy=True)
        return {"z_bottom_m": host[P_Z_BOTTOM], "z_top_m": host[P_Z_TOP], "v_bottom_m_s": host[P_V_BOTTOM],
                "v_top_m_s": host[P_V_TOP], "force_bottom_n": host[P_F_BOTTOM], "force_top_n": host[P_F_TOP]}


class Rollers:
    """Host access to the roller array of a :class:`State` (rigid cylinders along y)."""

    def __init__(self, state: State):
        self.state = state
        self._cpu = state.roller.device.is_cpu

    def set_velocity(self, index: int, vz_m_s: float) -> None:
        """Drive roller ``index`` along z at ``vz_m_s`` [m/s] (negative: down)."""
        host = self.state.roller.numpy()
        host[index * ROLLER_SLOTS + R_VZ] = float(vz_m_s)
        if not self._cpu:
            self.state.roller.assign(host)

    def read(self) -> np.ndarray:
        """(k, 5) per roller: centre x, z [m], radius [m], force on the roller x, z [N] (this step)."""
        host = np.array(self.state.roller.numpy(), copy=True).reshape(-1, ROLLER_SLOTS)[:self.state.roller_count]
        return host[:, [R_X, R_Z, R_RADIUS, R_FX, R_FZ]]
