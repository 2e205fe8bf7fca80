"""Parameters of the DLCA generator (thesis §5.2, Table 6), in SI units."""

from __future__ import annotations

import dataclasses

from ..config import param
from ..errors import InputError


@dataclasses.dataclass(frozen=True)
class DLCAParams:
    """Off-lattice diffusion-limited cluster-cluster aggregation in a periodic box."""

    particles: int = param(1200, unit="1", doc="number of primary particles N", gt=0)
    box_m: tuple[float, ...] = param((1.0e-7, 1.0e-7, 1.0e-7), unit="m", doc="periodic box edges (x, y, z)", gt=0.0, length=3)
    radius_mean_m: float = param(3.75e-9, unit="m", doc="mean of the Gaussian radius distribution", gt=0.0)
    radius_std_m: float = param(1.25e-9, unit="m", doc="standard deviation of the radius distribution", ge=0.0)
    radius_min_m: float = param(0.5e-9, unit="m", doc="radii below this are redrawn (truncated Gaussian)", gt=0.0)
    mobility_exponent: float = param(-0.55, unit="1", doc="alpha: cluster diffusivity proportional to size**alpha")
    step_length_m: float = param(3.0e-9, unit="m", doc="Delta: length of one random-walk move", gt=0.0)
    seed: int = param(1, unit="1", doc="random seed; the same seed gives the same structure", ge=0)
    stop: str = param("one_cluster", unit="-", doc="stop at one cluster, or at gelation (a cluster spans the box)",
                      choices=("one_cluster", "gelation"))
    contact_gap_fraction: float = param(0.01, unit="1", doc="pairs closer than this fraction of the smaller radius count as contacts", ge=0.0, lt=1.0)
    max_sweeps: int = param(2_000_000, unit="1", doc="safety cap on random-walk sweeps", gt=0)

    def validate(self, source: str, prefix: str) -> None:
        if self.radius_min_m >= self.radius_mean_m + 3 * self.radius_std_m:
            raise InputError(source, prefix + "radius_min_m", "is above almost every drawn radius",
                             "make radius_min_m smaller than radius_mean_m")

    @property
    def volume_fraction_expected(self) -> float:
        """Expected solid fraction [1] from the untruncated distribution: N*4/3*pi*E[r^3]/V."""
        import math
        mu, sd = self.radius_mean_m, self.radius_std_m
        e_r3 = mu ** 3 + 3 * mu * sd ** 2
        volume = self.box_m[0] * self.box_m[1] * self.box_m[2]
        return self.particles * 4.0 / 3.0 * math.pi * e_r3 / volume
