"""Three-point bending of a beam specimen (thesis §4.2 and §6.2; its future work, Ch. 7).

The beam is the bonded specimen itself: its length along x, its width b along y (the cell's y size)
and its thickness h along z (the particles' extent). Two fixed rollers support it from below at
x = centre ± L/2 and a loading nose at the centre pushes it down; all three are rigid, frictionless
cylinders along y (``kernels.eval_rollers``). The curve is read exactly as the laboratory's
(:mod:`aerowarp.lab.flexure`): the bottom-fibre stress σ = 3PL/(2bh²) from the nose load P, and the
bending strain ε = 6hΔ_b/L² from the nose deflection Δ with Eq. 5's shear correction, so that the
slope of σ against ε is Eq. 5's modulus.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import InputError
from ..lab.flexure import bending_strain, flexural_stress
from .compression import StrainPath

SUPPORT_LEFT, SUPPORT_RIGHT, NOSE = range(3)

THESIS_SPAN_TO_THICKNESS = 0.050 / 0.0139
"""Table 5's beams: span 50 mm over a square section of 13.9 mm (§4.2) [1]."""

MIN_BEAM_DIAMETERS = 13.0
"""Least beam thickness and width, in mean particle diameters [1]. A DLCA cell cut free at its sides must
be this thick to hold together as one bonded beam. At the thesis's solid fraction and span / thickness
3.6 (seeds 1-4): with 8 diameters the largest bonded piece holds 17-35 % of the particles and spans the
length on no seed, with 10 diameters 31-69 % and spans it on 2 of 4, with 13 diameters 72-79 % and
spans it on all 4."""


@dataclasses.dataclass(frozen=True)
class Beam:
    """The beam's support span L, width b, thickness h and mid-span x [m]."""

    span_m: float
    width_m: float
    thickness_m: float
    centre_x_m: float


def beam_of(specimen, span_fraction: float) -> Beam:
    """The beam a specimen makes: span = ``span_fraction`` x its cell length along x [m]."""
    length = float(specimen.box[0])
    return Beam(span_m=span_fraction * length, width_m=float(specimen.box[1]), thickness_m=specimen.height_m,
                centre_x_m=0.5 * length)


def beam_cell(box_m, particles: int, span_to_thickness: float, span_fraction: float,
              min_thickness_m: float = 0.0) -> tuple[list[float], int]:
    """The DLCA cell [m] and particle count of a beam at the density of a compression cell: a square
    section of the cell's x size (at least ``min_thickness_m``) for width (y) and thickness (z), and the
    length (x) that makes span / thickness = ``span_to_thickness`` with the supports at ``span_fraction``
    of the length."""
    x, y, z = (float(v) for v in box_m)
    side = max(x, min_thickness_m)
    length = span_to_thickness * side / span_fraction
    return [length, side, side], max(int(round(particles * length * side * side / (x * y * z))), 2)


def roller_positions(positions: np.ndarray, radii: np.ndarray, beam: Beam, roller_radius_m: float,
                     source: str = "scene") -> np.ndarray:
    """Rows (x, z, radius) [m] of the left and right supports and the nose, each just touching the beam:
    the highest support (lowest nose) position at which no particle overlaps it."""
    x, z, r = positions[:, 0], positions[:, 2], radii
    rows = []
    for index, centre in ((SUPPORT_LEFT, beam.centre_x_m - 0.5 * beam.span_m),
                          (SUPPORT_RIGHT, beam.centre_x_m + 0.5 * beam.span_m), (NOSE, beam.centre_x_m)):
        reach = r + roller_radius_m
        near = np.abs(x - centre) < reach
        if not near.any():
            raise InputError(source, "protocol.roller_radius_m",
                             f"no particle lies within reach of the roller at x = {centre:.4g} m",
                             "raise protocol.roller_radius_m, or change protocol.span_fraction")
        lift = np.sqrt(reach[near] ** 2 - (x[near] - centre) ** 2)
        height = float(np.max(z[near] + lift)) if index == NOSE else float(np.min(z[near] - lift))
        rows.append((centre, height, roller_radius_m))
    return np.asarray(rows, dtype=np.float64)


def nose_travel_per_strain(beam: Beam, poisson_ratio: float) -> float:
    """Nose deflection per unit bending strain [m]: L² [1 + k(1+ν)(h/L)²] / (6h) (inverse of ε = 6hΔ_b/L²)."""
    return 1.0 / float(bending_strain(1.0, beam.span_m, beam.thickness_m, poisson_ratio))


class ThreePointBending(StrainPath):
    """Push the nose down at ``speed_m_s`` through bending-strain targets [1] (module docstring).

    ``poisson_ratio`` [1] enters Eq. 5's shear correction of the strain (as in the laboratory analysis).
    """

    kernel_strain = False
    closing_per_speed = 1.0
    lateral_strain = False
    verb = "bend"

    def __init__(self, beam: Beam, targets, speed_m_s: float, ramp_steps: int = 0, poisson_ratio: float = 0.18):
        super().__init__(targets, speed_m_s, ramp_steps)
        self.beam = beam
        self.poisson_ratio = float(poisson_ratio)
        self.nose_z0 = np.nan

    def gauge_length(self, solver) -> float:
        return nose_travel_per_strain(self.beam, self.poisson_ratio)

    def start(self, solver, strain: float) -> None:
        self.nose_z0 = float(solver.rollers.read()[NOSE, 1])
        super().start(solver, strain)

    def _drive(self, speed_m_s: float) -> None:
        self._solver.rollers.set_velocity(NOSE, -speed_m_s)

    def measure(self, solver) -> dict:
        """strain [1] (bending, from the nose deflection), stress_pa [Pa] (the mean of the nose load and the
        support reactions as bottom-fibre stress), stress_bottom_pa (supports), stress_top_pa (nose),
        platen_gap_m: the vertical gap between the nose and the supports [m]."""
        x, z, radius, _, fz = solver.rollers.read().T
        beam = self.beam
        supports = -(fz[SUPPORT_LEFT] + fz[SUPPORT_RIGHT])
        bottom, top = (float(flexural_stress(load, beam.span_m, beam.width_m, beam.thickness_m)) for load in (supports, fz[NOSE]))
        deflection = self.nose_z0 - z[NOSE]
        return {"strain": float(bending_strain(deflection, beam.span_m, beam.thickness_m, self.poisson_ratio)),
                "stress_pa": 0.5 * (bottom + top), "stress_bottom_pa": bottom, "stress_top_pa": top,
                "platen_gap_m": float((z[NOSE] - radius[NOSE]) - 0.5 * (z[0] + z[1] + radius[0] + radius[1]))}
