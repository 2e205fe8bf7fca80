"""``aerowarp lab DATASET``: analyse a measured dataset and print the consistency report."""

from __future__ import annotations

import sys


def _strains(text: str) -> list[float]:
    from ..errors import InputError
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError("--stress-at", None, f"{text!r} is not a comma-separated list of strains",
                         "write e.g. --stress-at 0.1,0.3 (strains, dimensionless)") from None
    return values


def run(args) -> int:
    from ..lab.analysis import analyse_dataset
    from ..lab.dataset import load_dataset
    from ..lab.report import to_json, to_text
    from ..outputs import atomic_file

    dataset = load_dataset(args.dataset)
    analysis = analyse_dataset(dataset, _strains(args.stress_at) if args.stress_at else ())
    text = to_json(analysis) if args.json else to_text(analysis)
    if args.out:
        with atomic_file(args.out, overwrite=args.overwrite) as tmp:
            tmp.write_text(text, encoding="utf-8")
        print(f"wrote {args.out}", file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "lab", help="analyse a measured dataset (dataset.toml): moduli, strengths, flexure, scaling, consistency",
        description="Read a dataset.toml of measured tests (curves or scalar features, SI units), recompute "
                    "moduli, strengths, failure strains, flexural moduli (thesis Eq. 5), replicate statistics, "
                    "power-law exponents and trends, and print a consistency report against the stated values.")
    parser.add_argument("dataset", help="path of the dataset.toml")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a readable table")
    parser.add_argument("--stress-at", metavar="STRAINS", default="",
                        help="comma-separated strains [1] at which to report the stress of each curve")
    parser.add_argument("--out", metavar="PATH", help="write the report to PATH instead of stdout")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    parser.set_defaults(func=run)
