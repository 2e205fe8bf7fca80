"""Hidden-effect benchmark: can the diagnosis name an effect it did not see switched on?

Usage:  python benchmarks/hidden_effects.py [--per-effect 3] [--null 4] [--outside 1] [--executor serial]
        [--cache DIR] [--json out.json]
(the design is in aerowarp/fit/selftest.py; ``aerowarp selftest-diagnosis`` runs the same at its defaults).
Prints each case and the summary: top-1 accuracy, median error drop after add-effect, false-positive
rate on null cases, and the outside-library effect's verdict and regime. ``--cache DIR`` keeps the run
cache between invocations (the model's runs are shared by every case and every invocation).
"""

import argparse
import json
import sys
from pathlib import Path


def main() -> int:
    from aerowarp.fit import selftest
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--per-effect", type=int, default=3)
    parser.add_argument("--null", type=int, default=4)
    parser.add_argument("--outside", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--effects", default=None, metavar="NAME,NAME")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--executor", choices=("auto", "serial", "local"), default="auto")
    parser.add_argument("--replicates", type=int, default=selftest.REPLICATES, help="replicate specimens per synthetic test")
    parser.add_argument("--model-seeds", type=int, default=selftest.MODEL_SEEDS, help="model structure seeds in the diagnosis")
    parser.add_argument("--cache", type=Path, default=None, help="run-cache folder kept between invocations")
    parser.add_argument("--particles", type=int, default=None,
                        help="specimen size [balls] (default: the CI model's 300; the box scales to keep the solid fraction)")
    parser.add_argument("--speed", type=float, default=None, help="platen speed [m/s] instead of the CI model's platen step")
    parser.add_argument("--mass-scaling", action="store_true", help="PFC density scaling of the light balls")
    parser.add_argument("--observables", default=",".join(selftest.OBSERVED), metavar="NAME,NAME",
                        help="observables beside the stress in the synthetic curves ('' for stress only)")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    effects = [e.strip() for e in args.effects.split(",")] if args.effects else None
    out = selftest.run_selftest(args.per_effect, args.null, args.outside, args.seed, effects, args.workers, args.executor,
                                cache_folder=args.cache, model_seeds=args.model_seeds, replicates=args.replicates,
                                scene_raw=selftest.ci_scene(args.particles, args.speed, args.mass_scaling),
                                observed=tuple(o.strip() for o in args.observables.split(",") if o.strip()))
    for r in out["cases"]:
        print(f"case {r['case']:2d} hidden={r['hidden'] or 'none':<26} strength={r['strength']:<8.3g} verdict={r['verdict']:<11} "
              f"named={r['named'] or '-':<26} {'OK ' if r['correct'] else 'BAD'} drop={r.get('error_drop', float('nan')):.2f} "
              f"top={r['top_candidates'][:2]}")
    print(json.dumps(out["summary"], indent=2))
    print(f"{out['seconds']:.0f} s", file=sys.stderr)
    if args.json:
        args.json.write_text(json.dumps(out, indent=2, default=str) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
