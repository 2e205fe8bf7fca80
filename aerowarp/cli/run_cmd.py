"""``aerowarp run SCENE.toml --out DIR``: build (or load) the structure, bond it, run the protocol,
write the result folder (curve.csv, events.csv, summary.json) atomically."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..errors import InputError
from ..jsonable import dumps
from ..outputs import atomic_dir, refuse_overwrite
from ..record.options import add_recording_arguments, build_recorders
from ..scene import Scene, load_scene, parse_scene, parse_set
from ..structure.structure import load_structure
from ..warp_setup import check_device

# flag -> dotted scene path; each flag overrides the scene value and is validated like it
RUN_FLAGS = {
    "kn": ("material.kn_n_per_m", float, "ball normal stiffness kn [N/m]"),
    "ks": ("material.ks_n_per_m", float, "ball shear stiffness ks [N/m]"),
    "friction": ("material.friction", float, "ball friction coefficient [1]"),
    "bond_model": ("material.bond_model", str, "parallel, contact or none"),
    "bond_kn": ("material.bond_kn_pa_per_m", float, "parallel-bond normal stiffness [Pa/m]"),
    "bond_ks": ("material.bond_ks_pa_per_m", float, "parallel-bond shear stiffness [Pa/m]"),
    "bond_strength": (("material.bond_tensile_strength_pa", "material.bond_shear_strength_pa"), float,
                      "parallel-bond normal and shear strength [Pa]"),
    "density": ("material.density_kg_m3", float, "ball density [kg/m^3]"),
    "damping": ("material.damping", float, "Cundall local damping alpha [1]"),
    "dt_safety": ("material.dt_safety", float, "time-step safety factor [1]"),
    "strain": ("protocol.target_strain", float, "final strain of a compression run [1]"),
    "lateral": ("protocol.lateral", str, "free or periodic lateral sides"),
    "log_rows": ("protocol.log_rows", int, "about this many rows in curve.csv [1]"),
    "particles": ("structure.particles", int, "number of DLCA particles N [1]"),
    "seed": ("structure.seed", int, "random seed of the structure [1]"),
}
# mutually exclusive groups: setting one clears the others in the scene
LOADING_FLAGS = {
    "rate": ("loading_strain_rate_per_s", "numerical loading strain rate [1/s] (both platens together)"),
    "speed": ("platen_speed_m_s", "speed of each platen [m/s]"),
    "platen_step": ("platen_step_m", "platen displacement per time step [m]"),
}
RADIUS_FLAGS = {
    "bond_radius": ("bond_radius_m", "absolute parallel-bond radius [m]"),
    "bond_radius_ratio": ("bond_radius_ratio", "relative bond radius lambda_bar [1]"),
}


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``aerowarp run`` except the recording ones."""
    parser.add_argument("scene", type=Path, help="scene TOML file")
    parser.add_argument("--out", type=Path, required=True, help="result folder to write")
    parser.add_argument("--structure", type=Path, default=None,
                        help="structure .npz to use instead of generating one (any file in the structure format, "
                             "e.g. the YADE peer's packings; a file without 'periodic' is taken as non-periodic)")
    parser.add_argument("--overwrite", action="store_true", help="replace --out if it exists")
    parser.add_argument("--device", default=None, help="warp device, e.g. cpu or cuda:0")
    parser.add_argument("--quiet", action="store_true", help="no progress bar, no summary on stdout")
    group = parser.add_argument_group("scene overrides (SI units)")
    group.add_argument("--set", action="append", metavar="section.key=VALUE",
                       help="override any scene value, e.g. --set material.bond_strength_scale=0.1 (repeatable)")
    for flag, (_, kind, text) in RUN_FLAGS.items():
        group.add_argument("--" + flag.replace("_", "-"), dest=flag, type=kind, default=None, help=text)
    for flag, (_, text) in {**LOADING_FLAGS, **RADIUS_FLAGS}.items():
        group.add_argument("--" + flag.replace("_", "-"), dest=flag, type=float, default=None, help=text)
    group.add_argument("--cyclic", default=None, metavar="STRAINS",
                       help="cyclic run through comma-separated strain targets [1], e.g. 0.02,0,0.1,0.02,0.3")


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "run", help="run a virtual compression test and write its result folder",
        description="Build the DLCA structure of SCENE.toml (or load --structure), bond it, run the [protocol] "
                    "with the [material] micro-parameters and write curve.csv, events.csv and summary.json into "
                    "--out. Flags override scene values. Progress on stderr; a failed run leaves no folder.")
    add_run_arguments(parser)
    add_recording_arguments(parser)
    parser.set_defaults(func=run_run)


def scene_from_args(args: argparse.Namespace) -> Scene:
    """The scene with every given flag applied (validated like the file)."""
    scene = load_scene(args.scene, parse_set(args.set))
    raw = json.loads(json.dumps(scene.raw))  # deep copy of plain TOML data
    for flag, (path, _, _) in RUN_FLAGS.items():
        value = getattr(args, flag, None)
        if value is None:
            continue
        for dotted in (path if isinstance(path, tuple) else (path,)):
            section, key = dotted.split(".")
            raw.setdefault(section, {})[key] = value
    for group in (LOADING_FLAGS, RADIUS_FLAGS):
        section = "protocol" if group is LOADING_FLAGS else "material"
        chosen = [flag for flag in group if getattr(args, flag, None) is not None]
        if len(chosen) > 1:
            raise InputError("--" + chosen[1].replace("_", "-"), None, f"is given together with --{chosen[0].replace('_', '-')}",
                             "give only one of them")
        if chosen:
            table = raw.setdefault(section, {})
            for key, _ in group.values():
                table.pop(key, None)
            table[group[chosen[0]][0]] = getattr(args, chosen[0])
    if getattr(args, "cyclic", None):
        try:
            strains = [float(s) for s in args.cyclic.split(",") if s.strip()]
        except ValueError:
            raise InputError("--cyclic", None, f"'{args.cyclic}' is not a list of numbers", "write e.g. 0.02,0,0.1") from None
        raw.setdefault("protocol", {}).update(kind="cyclic", cyclic_strains=strains)
    return parse_scene(raw, scene.source)


def run_run(args: argparse.Namespace) -> int:
    from ..api import scene_protocol, simulate
    from ..protocols.quasi_static import quasi_static_warning

    scene = scene_from_args(args)
    structure = load_structure(args.structure) if args.structure is not None else None
    refuse_overwrite(args.out, args.overwrite, "result folder")
    protocol = scene_protocol(scene)
    with atomic_dir(args.out, args.overwrite) as folder:
        recorders = build_recorders(args, folder, max_strain=max(protocol.strain_path))
        result = simulate(scene, structure, recorders, progress=not args.quiet, device=check_device(args.device))
        result.write(folder)
    if not args.quiet:
        s = result.summary
        keys = ("n", "steps", "dt_s", "modulus_pa", "stress_at_40_pa", "stress_at_77_pa", "strength_pa", "bonds_initial",
                "bonds_broken", "detachments", "poisson_ratio", "particle_steps_per_s", "seconds")
        print(dumps({k: s.get(k) for k in keys}), file=sys.stdout)
        print(f"wrote {args.out}", file=sys.stderr)
    warning = quasi_static_warning(result.summary)
    if warning:
        print(f"warning: {args.out}: {warning}", file=sys.stderr)
    return 0
