"""``aerowarp calibrate``: fit micro-parameters to a measured dataset (thesis Fig. 14, §6.3)."""

from __future__ import annotations

import argparse
import sys

from ..errors import InputError
from ..outputs import atomic_dir, refuse_overwrite
from ..scene import load_scene
from ..scene import parse_set
from .sweep_cmd import add_executor_arguments, add_scene_arguments, executor_from_args

NOT_REACHED_EXIT = 3
"""Exit status of a calibration that could not reach the data (its outputs are still written)."""


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "calibrate", help="calibrate micro-parameters against measured data (first estimates, curves, least squares)",
        description="The thesis's calibration (Fig. 14): first estimates from Eqs. 1-4, calibration curves of "
                    "modulus and stress at 77 % against the first fitted parameter (Figs 24, 25), then a fit of the "
                    "--fit parameters to the measured modulus, stress at 77 %, stress at the onset of damage, failure "
                    "strain and curve, on each structure seed (each parameter by a bracketed root on the feature it "
                    "moves most; bounded least squares with a curve). Writes the calibrated scene, the curves (PNG + "
                    f"CSV), the fitted values with their spread over seeds and the remaining error per feature. "
                    f"Exit status {NOT_REACHED_EXIT} when the data cannot be reached.")
    add_scene_arguments(parser)
    parser.add_argument("--data", required=True, help="measured dataset (dataset.toml, see aerowarp/lab/README.md)")
    parser.add_argument("--test", default=None, help="id of the compression test to match (default: the first)")
    parser.add_argument("--fit", required=True, metavar="P1,P2,...",
                        help="parameters to fit: aliases (kn, ks, stiffness, bond_strength, friction, ...) or dotted paths")
    parser.add_argument("--features", default=None, metavar="F1,F2",
                        help="features to match (default: all measured of modulus_pa, stress_at_77_pa, "
                             "damage_onset_stress_pa, failure_strain)")
    parser.add_argument("--seeds", type=int, default=1, metavar="K", help="structure seeds to fit on (default 1)")
    parser.add_argument("--tolerance", type=float, default=0.05, help="largest relative error per feature [1] (default 0.05)")
    parser.add_argument("--max-evaluations", type=int, default=30, metavar="N",
                        help="least-squares evaluations per seed (default 30)")
    parser.add_argument("--bounds", action="append", metavar="NAME=LOW:HIGH",
                        help="bounds of a fitted parameter in its SI unit (default: estimate /100 to x100)")
    add_executor_arguments(parser)
    parser.set_defaults(func=run_calibrate_command)


def _bounds(items: list[str] | None) -> dict[str, tuple[float, float]]:
    out = {}
    for item in items or []:
        name, _, text = item.partition("=")
        try:
            low, high = (float(v) for v in text.split(":"))
        except ValueError:
            raise InputError("--bounds", item, "is not NAME=LOW:HIGH", "write e.g. --bounds kn=10:1000") from None
        out[name.strip()] = (low, high)
    return out


def run_calibrate_command(args: argparse.Namespace) -> int:
    from ..fit.calibrate import calibrate, target_from_dataset, write_calibration_outputs
    from ..lab.dataset import load_dataset

    refuse_overwrite(args.out, args.overwrite, "output folder")
    if args.seeds < 1 or args.max_evaluations < 1 or not 0 < args.tolerance < 1:
        raise InputError("--seeds/--max-evaluations/--tolerance", None, "out of range",
                         "give --seeds >= 1, --max-evaluations >= 1 and 0 < --tolerance < 1")
    scene = load_scene(args.scene, parse_set(args.set))
    target = target_from_dataset(load_dataset(args.data), args.test,
                                 [f.strip() for f in args.features.split(",")] if args.features else None)
    fit = [name.strip() for name in args.fit.split(",") if name.strip()]
    print(f"aerowarp calibrate: {scene.name} against {target.source}: "
          + ", ".join(f"{k} = {v:.4g}" for k, v in target.features.items()), file=sys.stderr)
    with executor_from_args(args) as executor:
        calibration = calibrate(scene, target, fit, executor, seeds=args.seeds, tolerance=args.tolerance,
                                max_evaluations=args.max_evaluations, bounds=_bounds(args.bounds))
    print("1. first estimates (thesis §5.3.6-5.3.7):")
    for e in calibration.estimates:
        print(f"   {e.path} = {e.value:.4g} {e.unit}   [{e.source}]")
    print("2. start of the fit:")
    for p in calibration.parameters:
        print(f"   {p.name} = {p.start:.4g} {p.unit} ({p.start_source}); bounds {p.lower:.3g} .. {p.upper:.3g}")
    print(f"3. fitted on {len(calibration.fits)} seed(s):")
    for p in calibration.parameters:
        print(f"   {p.name} = {calibration.values[p.name]:.4g} +- {calibration.spread[p.name]:.3g} {p.unit}")
    print("   remaining error: " + ", ".join(f"{k} {100 * v:+.2f} %" for k, v in calibration.errors.items()))
    with atomic_dir(args.out, overwrite=args.overwrite) as tmp:
        files = write_calibration_outputs(calibration, tmp)
    print(f"results: {args.out}/ ({', '.join(files)})")
    if executor.cache is not None:
        print(f"run cache: {executor.cache.folder}")
    if not calibration.reached:
        print("aerowarp calibrate: the calibration did NOT reach the data:\n  " + "\n  ".join(calibration.problems),
              file=sys.stderr)
        return NOT_REACHED_EXIT
    return 0
