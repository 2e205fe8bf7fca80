"""plan-test on a hidden-effect dataset: which extra test would tell the hidden effect from its look-alikes.

Usage:  python benchmarks/plan_test_demo.py --out DIR [--scene scenes/hidden_effects_bonded.toml]
        [--effect close_dead_ends --strength 0.6] [--against granular_hardening,rate_dependent_bonds,none]
        [--model-seeds 8] [--executor local --workers 2] [--cache DIR]

Makes the hidden-effect benchmark's synthetic data (``aerowarp.fit.selftest.write_dataset``: its three tests,
10 replicate specimens, 2 % correlated noise, on the first case's specimen seeds) with EFFECT switched on at
STRENGTH [its parameter's unit], diagnoses the scene against it, and runs plan-test for the hidden effect against
each effect of ``--against`` (``none``: would a test show it at all). Writes DIR/data/, DIR/diagnosis.json and
.txt, and DIR/plan_A_vs_B/ (plan.json, plan.txt, the figure); prints the verdict and each plan. The figures in
README.md (the loop, step 4) come from the defaults: 20 min on 2 cores from an empty cache (the data 1 min, the
diagnosis's 440 simulations 11.5 min, the first plan's 144 simulations 7 min).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from aerowarp.fit.cache import RunCache, default_cache_folder
from aerowarp.fit.compare import load_targets
from aerowarp.fit.diagnose import diagnose, format_report
from aerowarp.fit.executor import Executor
from aerowarp.fit.selftest import DATA_SEED_BASE, Case, library_effects, write_dataset
from aerowarp.fit.test_plan import pairs_from_diagnosis, plan_tests, write_plan
from aerowarp.jsonable import dumps
from aerowarp.outputs import atomic_dir
from aerowarp.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="output folder (refused if it exists)")
    parser.add_argument("--scene", type=Path, default=ROOT / "scenes/hidden_effects_bonded.toml")
    parser.add_argument("--effect", default="close_dead_ends", help="the hidden effect")
    parser.add_argument("--strength", type=float, default=0.6, help="its strength [its parameter's unit]")
    parser.add_argument("--against", default="granular_hardening,rate_dependent_bonds,none", metavar="NAME,NAME")
    parser.add_argument("--model-seeds", type=int, default=8,
                        help="model structure seeds of the diagnosis and the plan; its signatures run on as many more (default 8)")
    parser.add_argument("--executor", choices=("auto", "serial", "local"), default="auto")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--cache", type=Path, default=None, help="run cache (default: aerowarp's)")
    args = parser.parse_args()
    scene = load_scene(args.scene)
    case = Case(0, args.effect, args.strength, DATA_SEED_BASE)
    cache = RunCache(args.cache or default_cache_folder())
    with atomic_dir(args.out) as tmp, Executor(backend=args.executor, workers=args.workers, cache=cache) as executor:
        dataset = write_dataset(tmp / "data", case, scene, executor)
        report = diagnose(scene, load_targets(dataset), candidates=library_effects(), executor=executor,
                          model_seeds=args.model_seeds)
        (tmp / "diagnosis.json").write_text(dumps(report, indent=2) + "\n")
        (tmp / "diagnosis.txt").write_text(format_report(report) + "\n")
        print(f"hidden {args.effect} at {args.strength:g}: {report['verdict']['text']}")
        for other in [name.strip() for name in args.against.split(",") if name.strip()]:
            pairs = pairs_from_diagnosis(report, str(args.out / "diagnosis.json"), [args.effect, other])
            plan, observations = plan_tests(scene, pairs, executor, model_seeds=args.model_seeds)
            folder = tmp / f"plan_{args.effect}_vs_{other}"
            folder.mkdir()
            print("\n" + write_plan(folder, plan, observations))


if __name__ == "__main__":
    main()
