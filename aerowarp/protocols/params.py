"""The ``[protocol]`` section: the virtual test (uniaxial or cyclic compression, three-point bending) and its conditions."""

from __future__ import annotations

import dataclasses

from ..config import param
from ..errors import InputError
from ..structure.surface import NITROGEN_PROBE_RADIUS_M

TABLE7_PLATEN_STEP_M = 0.2e-10   # Table 7 "wall disp 0.2e-10 m": read as each platen's displacement per step
FLEXURE_MAX_STRAIN = 0.3         # a bending strain of 0.3 is a nose deflection of ~1.2 thicknesses at span / thickness 3.6


@dataclasses.dataclass(frozen=True)
class ProtocolParams:
    """Platen loading (numerical) and the laboratory conditions the run stands for.

    Loading speed: give at most one of ``platen_speed_m_s``, ``loading_strain_rate_per_s`` and
    ``platen_step_m``; with none, each platen moves Table 7's 0.2e-10 m per step. Both platens move,
    symmetrically. ``strain_rate_per_s`` and ``temperature_c`` are the test conditions this run
    represents (the nominal laboratory values the effects map to micro-parameters); the DEM itself
    cannot run at laboratory rates.
    """

    kind: str = param("compression", unit="-", doc="uniaxial compression to target_strain, cyclic through cyclic_strains, "
                      "or three-point bending (flexure) to the bottom-fibre strain target_strain",
                      choices=("compression", "cyclic", "flexure"))
    target_strain: float = param(0.77, unit="1", doc="final nominal strain of a compression run (thesis: 77 %), or final "
                                 "bottom-fibre bending strain of a flexure run", gt=0.0, lt=1.0)
    cyclic_strains: tuple[float, ...] = param((), unit="1", doc="strain targets of a cyclic run, in order (load, unload, reload, ...)",
                                              ge=0.0, lt=1.0)
    platen_speed_m_s: float | None = param(None, unit="m/s", doc="speed of each platen", gt=0.0)
    loading_strain_rate_per_s: float | None = param(None, unit="1/s", doc="numerical nominal strain rate (both platens together)", gt=0.0)
    platen_step_m: float | None = param(None, unit="m", doc="displacement of each platen per time step (Table 7 'wall disp')", gt=0.0)
    ramp_strain: float = param(0.005, unit="1", doc="the platen speed ramps up linearly while the first this much strain is "
                               "applied, so that the platens do not strike the specimen", ge=0.0, lt=1.0)
    lateral: str = param("free", unit="-", doc="lateral sides free, or periodic in x and y", choices=("free", "periodic"))
    span_fraction: float = param(0.8, unit="1", doc="flexure: support span L over the beam's length (its cell size along x)",
                                 gt=0.0, lt=1.0)
    roller_radius_m: float = param(5.0e-9, unit="m", doc="flexure: radius of the supports and the loading nose", gt=0.0)
    poisson_ratio: float = param(0.18, unit="1", doc="flexure: Poisson ratio in Eq. 5's shear correction of the "
                                 "bending strain (thesis §6.1: 0.18)", gt=-1.0, le=0.5)
    strain_rate_per_s: float = param(0.0035, unit="1/s", doc="laboratory strain rate this run represents (thesis §6.1)", gt=0.0)
    temperature_c: float = param(21.0, unit="degC", doc="test temperature this run represents", gt=-273.15)
    log_rows: int = param(1000, unit="1", doc="about this many rows in curve.csv", gt=1)
    surface_area_rows: int = param(20, unit="1", doc="about this many rows of curve.csv also measure the specific surface "
                                   "area (a BET counterpart, Table 4; ~50 ms per row at 2400 balls); 0: not measured", ge=0)
    surface_probe_radius_m: float = param(NITROGEN_PROBE_RADIUS_M, unit="m", doc="radius of the gas molecule that measures "
                                          "the surface area (N2: half of its 0.364 nm kinetic diameter)", ge=0.0)
    max_steps: int = param(50_000_000, unit="1", doc="safety cap on the number of time steps", gt=0)

    def validate(self, source: str, prefix: str) -> None:
        given = [name for name in ("platen_speed_m_s", "loading_strain_rate_per_s", "platen_step_m") if getattr(self, name) is not None]
        if len(given) > 1:
            raise InputError(source, prefix + given[1], f"is given together with {given[0]}",
                             "give one loading speed: platen_speed_m_s, loading_strain_rate_per_s or platen_step_m")
        if self.kind == "flexure" and self.target_strain > FLEXURE_MAX_STRAIN:
            raise InputError(source, prefix + "target_strain",
                             f"{self.target_strain:g} is no bending strain a beam survives (above {FLEXURE_MAX_STRAIN:g} "
                             "the nose travels past the beam's thickness; 0.77 is the compression default)",
                             "give the bottom-fibre bending strain, e.g. target_strain = 0.06 (Table 5 fails at ~0.034)")
        if self.kind == "flexure" and self.lateral != "free":
            raise InputError(source, prefix + "lateral", "must be \"free\" for a flexure run (the beam has free ends)",
                             'write lateral = "free"')
        if self.kind == "cyclic" and not self.cyclic_strains:
            raise InputError(source, prefix + "cyclic_strains", "is empty for a cyclic run",
                             "list the strain targets, e.g. cyclic_strains = [0.02, 0.0, 0.1, 0.02, 0.3]")

    @property
    def strain_path(self) -> tuple[float, ...]:
        """The strain targets [1] the platens visit in order."""
        return tuple(self.cyclic_strains) if self.kind == "cyclic" else (self.target_strain,)

    def ramp_steps(self, strain_per_step_at_speed: float) -> int:
        """Steps of the linear speed ramp that applies ``ramp_strain`` (at half the final speed on average),
        given the strain [1] one step at full speed adds."""
        import math

        return int(math.ceil(2.0 * self.ramp_strain / strain_per_step_at_speed))

    def platen_speed(self, dt_s: float, gauge_m: float, closing_per_speed: float) -> float:
        """Speed of each platen (or of the flexure nose) [m/s] from whichever loading speed is given: dt [s],
        the fixture's closing per unit strain ``gauge_m`` [m] (the platen gap) and how many times the speed
        it closes at (2 for two platens, 1 for the nose)."""
        if self.platen_speed_m_s is not None:
            return self.platen_speed_m_s
        if self.loading_strain_rate_per_s is not None:
            return self.loading_strain_rate_per_s * gauge_m / closing_per_speed
        step = self.platen_step_m if self.platen_step_m is not None else TABLE7_PLATEN_STEP_M
        return step / dt_s
