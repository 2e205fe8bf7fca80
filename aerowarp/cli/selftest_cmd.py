"""``aerowarp selftest-diagnosis``: the hidden-effect proof (benchmarks/hidden_effects.py runs the full size)."""

from __future__ import annotations

import json
from pathlib import Path


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "selftest-diagnosis", help="prove the diagnosis on synthetic data with a hidden effect",
        description="Make synthetic measurements with the simulator, one effect switched on at a random strength on "
                    "other structure seeds, with replicates and correlated noise; diagnose and add-effect; report "
                    "top-1 accuracy, error drop, false positives and the outside-library effect.")
    parser.add_argument("--per-effect", type=int, default=1, help="cases per library effect (default 1)")
    parser.add_argument("--null", type=int, default=2, help="null cases (default 2)")
    parser.add_argument("--outside", type=int, default=1, help="outside-library cases (default 1)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the case draw")
    parser.add_argument("--effects", default=None, metavar="NAME,NAME", help="only these hidden effects")
    parser.add_argument("--json", type=Path, default=None, help="write the results here")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--executor", choices=("auto", "serial", "local"), default="auto")
    parser.set_defaults(func=run)


def run(args) -> int:
    from ..fit.selftest import run_selftest
    effects = [e.strip() for e in args.effects.split(",")] if args.effects else None
    out = run_selftest(args.per_effect, args.null, args.outside, args.seed, effects, args.workers, args.executor)
    for r in out["cases"]:
        print(f"case {r['case']:2d} hidden={r['hidden'] or 'none':<26} verdict={r['verdict']:<11} named={r['named'] or '-':<26} "
              f"{'OK ' if r['correct'] else 'BAD'} drop={r.get('error_drop', float('nan')):.2f}")
    print(json.dumps(out["summary"], indent=2))
    if args.json:
        args.json.write_text(json.dumps(out, indent=2, default=str) + "\n")
    return 0
