"""``aerowarp compare``: simulate every measured test at its conditions and report the error by test, regime and feature."""

from __future__ import annotations

from ..outputs import atomic_dir
from .fit_common import add_common_arguments, executor_from_args, load_inputs


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "compare", help="compare a scene with measurements: error per test, per regime, per feature",
        description="Simulate every measured test of DATASET at its own strain rate, temperature and protocol, align the "
                    "curves (features where there are no curves) and write compare.json and one figure per test "
                    "(overlay and residual, regimes shaded). Regimes are detected from the measured curve.")
    add_common_arguments(parser, "output folder: compare.json and a figure per test")
    parser.set_defaults(func=run)


def run(args) -> int:
    from ..fit.compare import compare, error_table, write_comparison
    scene, targets = load_inputs(args)
    with atomic_dir(args.out, args.overwrite) as tmp, executor_from_args(args) as executor:
        comparison = compare(scene, targets, executor)
        write_comparison(comparison, tmp)
    print(error_table(comparison.errors()))
    for row in comparison.features():
        print(f"feature {row['test']}.{row['feature']}: measured {row['measured']:.4g}, simulated {row['simulated']:.4g} "
              f"({row['relative_error']:+.1%})")
    print(f"error (mean relative RMS over tests): {comparison.error():.3f}; wrote {args.out}/compare.json")
    return 0
