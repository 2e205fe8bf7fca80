"""``aerowarp add-effect``: fit an effect to the data, re-run, write the new scene, report the error before and after."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from .fit_common import add_common_arguments, executor_from_args, load_inputs, read_diagnosis


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "add-effect", help="fit an effect's strength to the data and write the scene with it",
        description="Fit EFFECT's strength to DATASET (and re-tune --retune base parameters), re-run every test and "
                    "print the error before and after per test and per regime. Writes the new scene to --out "
                    "(and OUT.json with the fit). Then run 'aerowarp diagnose' on the new scene again.")
    add_common_arguments(parser, "the new scene TOML file")
    parser.add_argument("effect", help="effect name (see docs/effects.md or 'aerowarp diagnose')")
    parser.add_argument("--retune", default="", metavar="PATH,PATH", help="base parameters to re-tune after the fit, e.g. material.kn_n_per_m")
    parser.add_argument("--start", type=float, default=None, help="first guess of the strength (e.g. the diagnosis's expected strength)")
    parser.add_argument("--diagnosis", type=Path, default=None, metavar="DIAGNOSIS_JSON",
                        help="the diagnosis.json that named EFFECT: its expected strength is the first guess (unless --start), "
                             "and the report compares the error drop achieved with the one it expected")
    parser.add_argument("--model-seeds", type=int, default=4, metavar="K",
                        help="the model is the mean over K structure seeds (default 4, as in diagnose: the error before "
                             "and after is then that of the model the diagnosis judged; 1 is 4x faster and noisier)")
    parser.set_defaults(func=run)


def run(args) -> int:
    from ..fit.add_effect import add_effect, expected_error_drop, write_scene
    from ..jsonable import dumps
    from ..outputs import atomic_file, refuse_overwrite
    if args.out.suffix != ".toml":
        raise InputError(str(args.out), None, "the new scene must be a .toml file", "give --out NEW_SCENE.toml")
    if args.model_seeds < 1:
        raise InputError("--model-seeds", None, f"must be at least 1, got {args.model_seeds}", "give a positive number")
    refuse_overwrite(args.out, args.overwrite, "new scene")
    refuse_overwrite(args.out.with_suffix(".json"), args.overwrite, "fit report")
    scene, targets = load_inputs(args)
    row = diagnosis_row(args.diagnosis, args.effect) if args.diagnosis else None
    start = args.start if args.start is not None or row is None else row["expected_strength"]
    retune = [p.strip() for p in args.retune.split(",") if p.strip()]
    with executor_from_args(args) as executor:
        outcome = add_effect(scene, args.effect, targets, executor, retune=retune, start=start,
                             model_seeds=args.model_seeds, expected_error_drop=expected_error_drop(row) if row else None)
    before, after = outcome.before.error(), outcome.after.error()
    header = (f"# Written by 'aerowarp add-effect {args.effect}' against {args.data}\n"
              f"# {outcome.strength_parameter} = {outcome.strength:.6g}; error {'fell' if after <= before else 'rose'} "
              f"from {before:.4f} to {after:.4f}\n")
    write_scene(args.out, outcome.scene, header, overwrite=args.overwrite)
    with atomic_file(args.out.with_suffix(".json"), overwrite=args.overwrite) as tmp:
        tmp.write_text(dumps(outcome.summary(), indent=2) + "\n")
    print(outcome.text())
    print(f"wrote {args.out}")
    return 0


def diagnosis_row(path: Path, effect: str) -> dict:
    """The candidate row of ``effect`` in the diagnosis report at ``path`` (an InputError naming the file otherwise)."""
    report = read_diagnosis(path)
    rows = report.get("candidates")
    if not isinstance(rows, list):
        raise InputError(str(path), "candidates", "is missing", "give the diagnosis.json written by 'aerowarp diagnose'")
    row = next((r for r in rows if isinstance(r, dict) and r.get("effect") == effect), None)
    if row is None or "expected_strength" not in row:
        raise InputError(str(path), "candidates", f"has no row for {effect}",
                         f"diagnose with {effect} among the candidates, or leave out --diagnosis")
    return row
