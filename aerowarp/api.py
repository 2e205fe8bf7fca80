"""The public API: one function runs a whole virtual experiment from a scene."""

from __future__ import annotations

import math
import time
from typing import Sequence

import numpy as np

from .dem.model import Model
from .dem.params import Material
from .dem.solver import Solver
from .dem.specimen import build_specimen
from .dem.state import State
from .effects.apply import apply_effects
from .errors import InputError
from .protocols.compression import StrainPath
from .protocols.damage_onset import damage_onset
from .protocols.flexure import ThreePointBending, beam_of, nose_travel_per_strain, roller_positions
from .protocols.params import ProtocolParams
from .protocols.quasi_static import QUASI_STATIC_LIMIT, loading_inertial_numbers
from .protocols.run import RunOutput, SurfaceAreaMeter, run_protocol
from .record.base import Recorder
from .result import Result
from .scene import Scene
from .structure.structure import Structure

ELASTIC_STRAIN = 0.04    # thesis §6.1: modulus from the initial linear part, < 4 % strain


def scene_material(scene: Scene) -> Material:
    """The scene's ``[material]`` section, or Table 7's defaults."""
    return scene.get("material") or Material()


def scene_protocol(scene: Scene) -> ProtocolParams:
    """The scene's ``[protocol]`` section, or the defaults (compression to 77 %)."""
    return scene.get("protocol") or ProtocolParams()


def prepare(scene: Scene, structure: Structure, device: str | None = None, force_effects: bool = False):
    """Specimen, model, state and solver for a scene and a structure (nothing run yet)."""
    material, protocol = scene_material(scene), scene_protocol(scene)
    material, structure = apply_effects(scene, material, protocol, structure)
    specimen = build_specimen(structure, material, protocol.lateral, source=scene.source)
    if specimen.bonds.size == 0 and material.bond_model != "none":
        raise InputError(scene.source, "material.bond_distance_factor", "no pair of particles is close enough to bond",
                         "check the structure's units (metres) or raise bond_distance_factor")
    model = Model.build(specimen, material, device, force_effects=force_effects)
    rollers = None
    if protocol.kind == "flexure":
        rollers = roller_positions(specimen.positions, specimen.radii, beam_of(specimen, protocol.span_fraction),
                                   protocol.roller_radius_m, scene.source)
    state = State.from_model(model, rollers=rollers)
    return model, state, Solver(model, state)


def make_protocol(params: ProtocolParams, model: Model) -> StrainPath:
    """The fixture's driver for the ``[protocol]`` section: the platens, or the nose of a three-point bend."""
    spec = model.specimen
    if params.kind == "flexure":
        beam = beam_of(spec, params.span_fraction)
        gauge, closing = nose_travel_per_strain(beam, params.poisson_ratio), ThreePointBending.closing_per_speed
    else:
        gauge, closing = spec.height_m, StrainPath.closing_per_speed
    speed = params.platen_speed(model.dt, gauge, closing)
    ramp = params.ramp_steps(closing * speed * model.dt / gauge)
    if params.kind == "flexure":
        return ThreePointBending(beam, params.strain_path, speed, ramp, params.poisson_ratio)
    return StrainPath(params.strain_path, speed, ramp)


def poisson_ratio(strain, lateral_strain, max_strain: float = ELASTIC_STRAIN) -> float:
    """Poisson ratio [1] of the elastic part: least-squares slope of lateral expansion against axial
    compression for strains up to ``max_strain`` on the first loading branch (NaN if undefined)."""
    strain, lateral = np.asarray(strain, float), np.asarray(lateral_strain, float)
    rising = np.maximum.accumulate(strain) == strain
    keep = rising & (strain <= max_strain) & np.isfinite(lateral)
    if keep.sum() < 3 or np.ptp(strain[keep]) == 0:
        return float("nan")
    return float(np.polyfit(strain[keep], lateral[keep], 1)[0])


def summarize(scene: Scene, model: Model, run: RunOutput, structure: Structure, setup_s: float, path: StrainPath) -> dict:
    """The summary.json scalars (modulus, stresses, bonds, speed, conditions) and the scene table; a
    flexure run adds ``flexural_modulus_pa``, ``flexural_strength_pa`` and its beam [m]."""
    from .lab.compression import initial_modulus, strength, stress_at

    protocol = scene_protocol(scene)
    curve = run.curve
    strain, stress = curve["strain"], curve["stress_pa"]
    peak, peak_strain = strength(strain, stress)
    at40, at77 = stress_at(strain, stress, [0.40, 0.77])
    spec = model.specimen
    speed = path.speed
    kinds = [e["kind"] for e in run.events]
    breaks = [e for e in run.events if e["kind"] == "bond_break"]
    radii = np.asarray(spec.radii, float)
    loading_rate = path.loading_strain_rate
    inertial = loading_inertial_numbers(strain, stress, loading_rate, diameter_m=2.0 * float(np.mean(radii)),
                                        density_kg_m3=float(np.sum(model.mass_np) / np.sum(4.0 / 3.0 * np.pi * radii ** 3)),
                                        ramp_strain=protocol.ramp_strain, elastic_strain=ELASTIC_STRAIN)
    modulus = initial_modulus(strain, stress, max_strain=ELASTIC_STRAIN)
    surface = curve["specific_surface_area_m2_per_kg"][np.isfinite(curve["specific_surface_area_m2_per_kg"])]
    flexure = {}
    if isinstance(path, ThreePointBending):
        flexure = {"flexural_modulus_pa": modulus, "flexural_strength_pa": peak, "span_m": path.beam.span_m,
                   "width_m": path.beam.width_m, "thickness_m": path.beam.thickness_m}
    return {
        "modulus_pa": modulus, **flexure,
        "stress_at_40_pa": float(at40), "stress_at_77_pa": float(at77),
        "strength_pa": peak, "strength_strain": peak_strain,
        "final_strain": float(strain[-1]), "final_stress_pa": float(stress[-1]),
        "bonds_initial": int(len(spec.bonds)), "bonds_broken": len(breaks),
        "bonds_broken_tension": sum(1 for e in run.events if e.get("mode") == "tension"),
        "bonds_broken_shear": sum(1 for e in run.events if e.get("mode") == "shear"),
        **damage_onset([e["step"] for e in breaks], [e["strain"] for e in breaks], len(spec.bonds),
                       curve["step"], stress),
        "detachments": int(kinds.count("detachment")),
        "detached_particles": int(sum(e.get("size", 0) or 0 for e in run.events if e["kind"] == "detachment")),
        "poisson_ratio": poisson_ratio(strain, curve["lateral_strain"]),
        "specific_surface_area_initial_m2_per_kg": float(surface[0]) if surface.size else None,
        "specific_surface_area_final_m2_per_kg": float(surface[-1]) if surface.size else None,
        "particle_steps_per_s": spec.n * run.steps / run.seconds if run.seconds > 0 else float("nan"),
        "steps": run.steps, "dt_s": model.dt, "critical_dt_s": model.critical_dt, "seconds": run.seconds,
        "setup_seconds": setup_s, "neighbour_builds": run.neighbour_builds,
        "n": spec.n, "seed": int(structure.metadata.get("seed", scene.structure.seed)),
        "height_m": spec.height_m, "area_m2": spec.area_m2, "porosity": spec.porosity,
        "pairs_dropped_at_sides": spec.dropped_pairs,
        "main_component_particles": int(spec.main_component.sum()),
        "platen_speed_m_s": speed, "loading_strain_rate_per_s": loading_rate,
        "platen_step_m": speed * model.dt,
        **inertial, "quasi_static": bool(all(v < QUASI_STATIC_LIMIT for v in inertial.values())),
        "strain_rate_per_s": protocol.strain_rate_per_s, "temperature_c": protocol.temperature_c,
        "device": model.device, "scene": dict(scene.raw),
    }


def surface_meter(protocol: ProtocolParams, material: Material) -> SurfaceAreaMeter | None:
    """The run's surface-area measurement (``protocol.surface_area_rows`` of the logged rows), or None when off."""
    if protocol.surface_area_rows == 0:
        return None
    every = max(1, math.ceil(protocol.log_rows / protocol.surface_area_rows))
    return SurfaceAreaMeter(material.skeletal_density_kg_m3, protocol.surface_probe_radius_m, every)


def simulate(scene: Scene, structure: Structure | None = None, recorders: Sequence[Recorder] = (), progress: bool = False,
             device: str | None = None) -> Result:
    """Run the scene's experiment. Without ``structure`` one is generated from ``[structure]`` (DLCA).

    Returns a :class:`~aerowarp.result.Result`: curve (strain [1], stress_pa [Pa], bonds, contacts,
    kinetic energy [J], lateral strain [1], ...), bond-break and detachment events, and the summary."""
    started = time.perf_counter()
    if structure is None:
        from .structure.dlca import generate_dlca

        structure = generate_dlca(scene.structure, device)
    model, state, solver = prepare(scene, structure, device)
    protocol_params = scene_protocol(scene)
    protocol = make_protocol(protocol_params, model)
    setup = time.perf_counter() - started
    run = run_protocol(solver, protocol, recorders, progress=progress, log_rows=protocol_params.log_rows,
                       max_steps=protocol_params.max_steps, source=scene.source,
                       surface=surface_meter(protocol_params, model.material))
    summary = summarize(scene, model, run, structure, setup, protocol)
    for recorder in recorders:
        recorder.finish(run.final_frame, summary)
    return Result(curve=run.curve, events=run.events, summary=summary)
