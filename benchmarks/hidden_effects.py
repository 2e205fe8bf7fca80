"""Hidden-effect benchmark: can the diagnosis name an effect it did not see switched on?

Usage:  python benchmarks/hidden_effects.py [--per-effect 3] [--null 4] [--outside 1] [--json out.json]
(the same as ``aerowarp selftest-diagnosis``; see aerowarp/fit/selftest.py for the design).
Prints each case and the summary: top-1 accuracy, median error drop after add-effect, false-positive
rate on null cases, and the outside-library effect's verdict and regime.
"""

import argparse
import sys
from pathlib import Path


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--per-effect", type=int, default=3)
    parser.add_argument("--null", type=int, default=4)
    parser.add_argument("--outside", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--effects", default=None)
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    from aerowarp.cli import main as cli
    argv = ["selftest-diagnosis", "--per-effect", str(args.per_effect), "--null", str(args.null), "--outside", str(args.outside),
            "--seed", str(args.seed)]
    if args.effects:
        argv += ["--effects", args.effects]
    if args.workers:
        argv += ["--workers", str(args.workers)]
    if args.json:
        argv += ["--json", str(args.json)]
    return cli(argv)


if __name__ == "__main__":
    sys.exit(main())
