"""Are the diagnosis's tests calibrated? Its residual-segment t statistics on datasets with nothing hidden.

Usage:  python benchmarks/null_calibration.py [--scene MODEL.toml] [--particles 800] [--model-seeds 24] [--signature-seeds 8]
        [--nulls 20] [--draws 1] [--first-draw 0] [--densification] [--set section.key=VALUE ...] [--executor local]
        [--workers 2] [--cache DIR]

It makes the hidden-effect benchmark's null datasets of each draw (aerowarp/fit/selftest.py: ``make_cases(0, NULLS, 0,
seed=DRAW)``, the same data and model seeds as ``hidden_effects.py --per-effect 0 --null NULLS --outside 0 --seed DRAW``),
diagnoses each and prints:

- per compared quantity, the spread (standard deviation) of every residual-segment t after the base re-tune,
  against the Student t law's at the median dof, and the share beyond |t| > 3: a calibrated test has the law's
  spread; a wider one means the measured noise (replicates, model seeds) is estimated low;
- the segments whose t, averaged over the null datasets, lies furthest from 0: every null dataset of a draw is
  compared with the *same* model mean, so a chance offset of that mean shows in all of them alike (its spread over
  the segments is reported too);
- each candidate's t, its mean and spread over the null datasets, and its mean in each draw: the law's are 0 and 1;
  a draw's model-mean offset shows as that draw's mean away from 0 (more model seeds shrink it), and an offset the
  same in every draw is systematic;
- with several draws, each candidate's variance of t between draws (from the draws' means, less their within-draw
  part) against the share f of its noise that the model's seeds make (``model_noise_share`` in the report): a
  calibrated model term gives f, or up to (K - 1) / (K - 3) times f for the Student law of K seeds' estimate; a larger
  one means the model mean's chance offset is counted short. Each draw's own f is printed too: a draw whose K seeds
  happened to scatter little along a candidate's direction has a low f, and its offset, in t, counts for more;
- the datasets flagged (an effect named or an unexplained residual): the benchmark's false positives, per draw and in
  all. A draw's null datasets share its model mean, so only several draws (``--draws``, each on its own model seeds)
  sample the rate over model draws as well as data.

With ``--cache`` pointing at a benchmark's run cache the simulations are already there.
"""

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy import stats


def main() -> int:
    from aerowarp.fit import selftest
    from aerowarp.fit.cache import RunCache
    from aerowarp.fit.compare import load_targets
    from aerowarp.fit.diagnose import diagnose
    from aerowarp.fit.executor import Executor
    from aerowarp.scene import parse_set, read_scene_table

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scene", type=Path, default=None, help="the model scene (default: the CI model)")
    parser.add_argument("--particles", type=int, default=None, help="specimen size [balls] (default: the scene's)")
    parser.add_argument("--model-seeds", type=int, default=selftest.MODEL_SEEDS, help="model structure seeds")
    parser.add_argument("--signature-seeds", type=int, default=selftest.SIGNATURE_SEEDS,
                        help="structure seeds of the signatures and base sensitivities")
    parser.add_argument("--nulls", type=int, default=20, help="null datasets per draw")
    parser.add_argument("--draws", type=int, default=1, help="draws, each with its own model seeds and specimens")
    parser.add_argument("--first-draw", type=int, default=0, help="the first draw's seed (as hidden_effects.py --seed)")
    parser.add_argument("--densification", action="store_true", help="the design also compresses to 77 %% (as the benchmark's)")
    parser.add_argument("--set", action="append", metavar="section.key=VALUE",
                        help="override a value of the model scene, e.g. --set structure.seed=101 (other model seeds)")
    parser.add_argument("--executor", choices=("auto", "serial", "local"), default="auto")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--cache", type=Path, default=None, help="run-cache folder kept between invocations")
    args = parser.parse_args()

    raw = read_scene_table(args.scene) if args.scene is not None else None
    scene = selftest.model_scene(selftest.model_table(args.particles, raw=raw))
    scene = scene.with_overrides(parse_set(args.set)) if args.set else scene
    candidates = selftest.library_effects()
    design = selftest.benchmark_design(densification=args.densification)
    t_by_quantity: dict[str, list[float]] = {}
    t_by_segment: dict[tuple, list[float]] = {}
    t_by_candidate: dict[str, dict[int, list[float]]] = {}
    model_share_by_candidate: dict[str, dict[int, list[float]]] = {}
    dofs, flagged = [], []
    draws = range(args.first_draw, args.first_draw + args.draws)
    with tempfile.TemporaryDirectory(prefix="aerowarp-null-") as tmp:
        cache = RunCache(args.cache or Path(tmp) / "cache")
        with Executor(backend=args.executor, workers=args.workers, cache=cache, progress=True) as executor:
            for draw, case in ((draw, case) for draw in draws for case in selftest.make_cases(0, args.nulls, 0, seed=draw)):
                model = selftest.draw_model_scene(scene, draw)
                targets = load_targets(selftest.write_dataset(Path(tmp) / f"draw_{draw}_null_{case.index:02d}", case, model,
                                                              executor, design=design))
                report = diagnose(model, targets, candidates=candidates, executor=executor, model_seeds=args.model_seeds,
                                  signature_seeds=args.signature_seeds)
                for row in report["residual_segments_after_base_retune"]:
                    t_by_quantity.setdefault(row["quantity"], []).append(row["t"])
                    t_by_segment.setdefault((row["test"], row["quantity"], row["regime"], row["shape"]), []).append(row["t"])
                    dofs.append(row["dof"])
                for row in report["candidates"]:
                    t_by_candidate.setdefault(row["effect"], {}).setdefault(draw, []).append(row["t"])
                    model_share_by_candidate.setdefault(row["effect"], {}).setdefault(draw, []).append(row["model_noise_share"])
                if report["verdict"]["kind"] != "none":
                    flagged.append((draw, case.index, report["verdict"]["text"][:100]))

    dof = float(np.median(dofs))
    law = float(np.sqrt(dof / (dof - 2.0))) if dof > 2 else float("inf")
    print(f"\n{scene.structure.particles} particles, {args.model_seeds} model seeds, {args.signature_seeds} signature seeds, "
          f"{args.nulls} null datasets in each of {args.draws} draws; "
          f"residual-segment t after the base re-tune (Student t law at the median dof {dof:.1f}: spread {law:.2f}, "
          f"share beyond |t| > 3 {2 * stats.t(dof).sf(3.0):.3f})")
    for quantity, ts in t_by_quantity.items():
        ts = np.asarray(ts)
        print(f"  {quantity:24s} {ts.size:5d} segments  spread {ts.std():.2f}  |t| > 3: {np.mean(np.abs(ts) > 3):.3f}  "
              f"max |t| {np.abs(ts).max():.1f}")
    total = args.nulls * args.draws
    means = sorted(((float(np.mean(v)), key) for key, v in t_by_segment.items() if len(v) == total), key=lambda r: -abs(r[0]))
    print(f"segment t averaged over the null datasets (the shared model mean's offset): spread {np.std([m for m, _ in means]):.2f} "
          f"over {len(means)} segments present in all; furthest from 0:")
    for mean, key in means[:5]:
        print(f"  {mean:+.2f}  {' '.join(key)}")
    print("candidates' t (one-sided towards the effect; mean and spread over the null datasets, and each draw's mean; "
          "law: 0 and 1):")
    for name, by_draw in sorted(t_by_candidate.items(), key=lambda item: -abs(np.mean([*item[1].values()]))):
        ts = np.concatenate(list(by_draw.values()))
        print(f"  {name:26s} mean {np.mean(ts):+.2f}  spread {np.std(ts):.2f}  max {np.max(ts):+.1f}  draws' means "
              + " ".join(f"{np.mean(v):+.1f}" for v in by_draw.values()))
    if args.draws >= 2 and args.nulls >= 2:
        inflation = (args.model_seeds - 1) / (args.model_seeds - 3) if args.model_seeds > 3 else float("inf")
        print(f"the draws' model-mean offsets: the variance of a candidate's t between draws (the draws' means' variance less "
              f"their within-draw part), against the model seeds' share f of its noise (calibrated: between f and "
              f"f x {inflation:.2f}, the Student law of {args.model_seeds} seeds):")
        for name, by_draw in t_by_candidate.items():
            means = [np.mean(v) for v in by_draw.values()]
            within = np.mean([np.var(v, ddof=1) for v in by_draw.values()])
            between = float(np.var(means, ddof=1) - within / args.nulls)
            shares = model_share_by_candidate[name]
            print(f"  {name:26s} between {between:+.2f}  f {np.mean([*shares.values()]):.2f}  draws' f "
                  + " ".join(f"{np.mean(v):.2f}" for v in shares.values()))
    counts = [sum(d == draw for d, _, _ in flagged) for draw in draws]
    print(f"flagged: {len(flagged)}/{total} (per draw: {', '.join(map(str, counts))})"
          + "".join(f"\n  draw {draw} null {index}: {text}" for draw, index, text in flagged))
    return 0


if __name__ == "__main__":
    sys.exit(main())
