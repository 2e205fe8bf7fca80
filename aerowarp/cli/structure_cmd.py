"""``aerowarp structure`` (generate a DLCA structure from a scene) and ``aerowarp analyze`` (analyse any structure file)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..warp_setup import check_device
from ..outputs import refuse_overwrite
from ..scene import load_scene
from ..structure import load_structure
from ..structure.analysis import analyze_structure
from ..structure.dlca import generate_dlca

# flag name -> dotted scene path; each flag overrides the scene value and is validated like it
STRUCTURE_FLAGS = {
    "particles": "structure.particles",
    "box": "structure.box_m",
    "seed": "structure.seed",
    "radius_mean": "structure.radius_mean_m",
    "radius_std": "structure.radius_std_m",
    "step": "structure.step_length_m",
    "mobility": "structure.mobility_exponent",
    "stop": "structure.stop",
}


def register(subparsers) -> None:
    make = subparsers.add_parser(
        "structure", help="generate a DLCA aerogel structure from a scene and write it as .npz",
        description="Generate a DLCA structure (thesis §5.2, Table 6) from the [structure] section of SCENE.toml, "
                    "write it atomically to --out and print a JSON summary (porosity, fractal dimension, "
                    "coordination, dead ends) on stdout. Progress goes to stderr.")
    make.add_argument("scene", type=Path, help="scene TOML file")
    make.add_argument("--out", type=Path, required=True, help="structure file to write (.npz)")
    make.add_argument("--particles", type=int, help="number of primary particles N [1]")
    make.add_argument("--box", type=float, nargs=3, metavar=("LX", "LY", "LZ"), help="periodic box edges [m]")
    make.add_argument("--seed", type=int, help="random seed [1]")
    make.add_argument("--radius-mean", type=float, metavar="M", help="mean particle radius [m]")
    make.add_argument("--radius-std", type=float, metavar="M", help="standard deviation of the radius [m]")
    make.add_argument("--step", type=float, metavar="M", help="random-walk step length Delta [m]")
    make.add_argument("--mobility", type=float, metavar="A", help="mobility exponent alpha [1]: D ~ size**alpha")
    make.add_argument("--stop", choices=("one_cluster", "gelation"), help="stop at one cluster or at gelation")
    make.add_argument("--device", help="warp device, e.g. cpu or cuda:0 (default: warp's default device)")
    make.add_argument("--overwrite", action="store_true", help="replace --out if it exists")
    make.add_argument("--quiet", action="store_true", help="no progress bar")
    make.set_defaults(func=run_structure)

    analyze = subparsers.add_parser(
        "analyze", help="analyse a structure file: porosity, g(r), coordination, dead ends, fractal dimension",
        description="Analyse any structure .npz (positions [m], radii [m], box [m]; contacts optional). "
                    "A file without a 'periodic' array (e.g. the YADE peer's packings) is treated as a free, "
                    "non-periodic box unless --periodic is given.")
    analyze.add_argument("structure", type=Path, help="structure file (.npz)")
    analyze.add_argument("--json", action="store_true", help="print JSON instead of a table")
    analyze.add_argument("--periodic", action=argparse.BooleanOptionalAction, default=None,
                         help="treat the box as periodic on all axes (--periodic) or on none (--no-periodic); "
                              "default: the file's 'periodic' array, or non-periodic when it has none")
    analyze.add_argument("--gap-fraction", type=float, metavar="F",
                         help="find contacts anew: pairs with gap <= F x smaller radius [1] "
                              "(default: the file's contacts, else its generator's tolerance, else 0.01)")
    analyze.set_defaults(func=run_analyze)


def _check_output(path: Path, overwrite: bool) -> None:
    """Fail before the (long) generation rather than after it."""
    refuse_overwrite(path, overwrite, "structure file")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(str(path), None, f"folder {parent} does not exist", "create it first or choose another path")


def run_structure(args) -> int:

    overrides = {path: getattr(args, flag) for flag, path in STRUCTURE_FLAGS.items()}
    if overrides["structure.box_m"] is not None:
        overrides["structure.box_m"] = list(overrides["structure.box_m"])
    scene = load_scene(args.scene, overrides=overrides)
    _check_output(args.out, args.overwrite)
    device = check_device(args.device)
    start = time.perf_counter()
    structure = generate_dlca(scene.structure, device=device, progress=not args.quiet, source=str(args.scene))
    generated = time.perf_counter()
    report = analyze_structure(structure)
    structure.save(args.out, overwrite=args.overwrite)
    summary = {"out": str(args.out), "scene": str(args.scene), "seed": scene.structure.seed, **report,
               "seconds": time.perf_counter() - start, "generate_seconds": generated - start}
    print(json.dumps(summary, indent=2))
    return 0


def _periodicity(path: Path, flag: bool | None) -> tuple[tuple[bool, bool, bool] | None, str]:
    """The periodicity to analyse with (None: keep what load_structure read) and where it came from."""
    if flag is not None:
        return (flag,) * 3, "--periodic" if flag else "--no-periodic"
    with np.load(path, allow_pickle=False) as data:
        in_file = "periodic" in data.files
    return None, "file" if in_file else "assumed: the file has no 'periodic' array (pass --periodic to wrap the box)"


def run_analyze(args) -> int:
    structure = load_structure(args.structure)
    periodic, origin = _periodicity(args.structure, args.periodic)
    if periodic is not None:
        structure = dataclasses.replace(structure, periodic=periodic)
    if args.gap_fraction is not None and not 0 <= args.gap_fraction < 1:
        raise InputError("--gap-fraction", None, f"{args.gap_fraction} is outside [0, 1)", "give a fraction such as 0.01")
    start = time.perf_counter()
    report = {"file": str(args.structure), **analyze_structure(structure, gap_fraction=args.gap_fraction),
              "periodic_from": origin}
    report["seconds"] = time.perf_counter() - start
    print(json.dumps(report, indent=2) if args.json else format_report(report))
    return 0


def _number(value, unit: str = "", digits: int = 4) -> str:
    if value is None:
        return "-"
    return f"{value:.{digits}g} {unit}".rstrip()


def _per_gram(per_kg: float | None) -> float | None:
    return None if per_kg is None else per_kg / 1e3


def _fractal_text(fit: dict) -> str:
    if fit.get("dimension") is None:
        return f"- ({fit.get('reason', 'not computed')})"
    low, high = fit["fit_range_m"]
    clipped = ", top clipped to half the box" if fit.get("clipped_to_half_box") else ""
    return f"{fit['dimension']:.3f}  (fit over {low:.3g}..{high:.3g} m, {fit['points']} points{clipped})"


def format_report(report: dict) -> str:
    """The analysis as an aligned two-column text table."""
    from ..structure.surface import SILICA_DENSITY_KG_M3
    dead = report["dead_ends"]
    fractal = report["fractal_dimension"]
    histogram = ", ".join(f"{k}:{v}" for k, v in sorted(report["coordination_histogram"].items(), key=lambda kv: int(kv[0])))
    rows = [
        ("file", report["file"]),
        ("particles", str(report["n"])),
        ("box", " x ".join(f"{x:.4g}" for x in report["box_m"]) + " m"),
        ("periodic", f"{report['periodic']} ({report['periodic_from']})"),
        ("radius mean / std", f"{_number(report['radius_mean_m'], 'm')} / {_number(report['radius_std_m'], 'm')}"),
        ("porosity", _number(report["porosity"])),
        ("volume fraction", _number(report["volume_fraction"])),
        ("fractal dim. (gyration)", _fractal_text(fractal.get("gyration", {}))),
        ("fractal dim. (correlation)", _fractal_text(fractal.get("correlation", {}))),
        ("contacts", f"{report['contacts']} ({report['contacts_source']})"),
        ("mean coordination", _number(report["mean_coordination"])),
        ("coordination histogram", histogram),
        ("clusters", f"{report['clusters']} (largest {report['largest_cluster']}, "
                     f"{100 * report['largest_cluster_fraction']:.1f} %)"),
        ("backbone", f"{dead['backbone']} ({100 * dead['backbone_fraction']:.1f} %)"),
        ("dead ends (outside backbone)", f"{dead['outside_backbone']} ({100 * report['dead_end_fraction']:.1f} %)"),
        ("  dangling trees", f"{dead['dangling']} ({100 * report['dangling_fraction']:.1f} %)"),
        ("  loops hanging by a bridge", str(dead["dead_end_loops"])),
        ("  isolated", str(dead["isolated"])),
        ("bridges / independent loops", f"{dead['bridges']} / {dead['independent_loops']}"),
        ("g(r) first peak", _number(report["g_r_first_peak_m"], "m")),
        ("N2-accessible surface", f"{_number(report['n2_accessible_surface_fraction'])} of the particles' area, "
                                  f"{_number(_per_gram(report['specific_surface_area_silica_m2_per_kg']), 'm^2/g')} "
                                  f"at silica's {SILICA_DENSITY_KG_M3:g} kg/m^3"),
        ("seconds", _number(report["seconds"], "s", 3)),
    ]
    width = max(len(label) for label, _ in rows)
    lines = [f"{label:<{width}}  {value}" for label, value in rows]
    lines += [f"note: {note}" for note in report["notes"]]
    return "\n".join(lines)
