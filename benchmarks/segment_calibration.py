"""Are the residual-segment t-tests calibrated when the working covariance comes from the replicates they test?

Usage:  python benchmarks/segment_calibration.py [--repeats 1000] [--replicates 10] [--seed 0]

Each repeat makes Gaussian replicate curves of a cyclic compression along the benchmark's path (aerowarp/fit/selftest.py:
DESIGN's cyclic test, 0 -> 25 % -> 12 % -> 50 % -> 35 % -> 70 %): a noise-free stress curve times a log-normal level
per specimen (15 %), plus correlated noise of 2 % of the scale over 0.03 of the path (``selftest.measured``, as the
benchmark's data). It loads them as a dataset (``aerowarp.fit.compare.load_targets``: the diagnosis's blocks, regimes,
log scale and working covariance), and t-tests every residual segment of the mean against the noise-free curve
(``aerowarp.fit.diagnose.residual_segments``, the variance from the replicates, n - 1 dof). Two working covariances:

- *own*: as the diagnosis has it, the working sigma (a log-linear trend in each regime, in the statistics' log
  units: ``aerowarp.fit.log_scale.log_block``), correlation length and level-shift share estimated from the same
  replicates the test is run on;
- *cross-fitted*: the same estimates from an independent set of replicates, so that the test direction does not
  depend on the noise it is tested against.

It prints each one's spread of t and its shares beyond |t| > 3 and 5 against the Student law's. A calibrated test has
the law's; an *own* excess is what choosing the directions with the replicates they are tested against costs (with
the working sigma point by point, as before session 31: 7 % more spread, 1.6 times the share beyond |t| > 5; with the
trend, 4 % and the law's tails).
"""

import argparse
import dataclasses
import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy import stats

TURNING_STRAINS = (0.25, 0.12, 0.5, 0.35, 0.7)
"""Turning strains [1] of the cyclic test (selftest.DESIGN's)."""


def strain_path(points_per_unit: int = 80) -> np.ndarray:
    """The cyclic path's strain [1], evenly spaced in strain travelled."""
    legs = [np.linspace(a, b, max(2, int(abs(b - a) * points_per_unit)))[1:] for a, b in zip((0.0,) + TURNING_STRAINS[:-1], TURNING_STRAINS)]
    return np.concatenate([[0.0], *legs])


def noise_free_stress(strain: np.ndarray) -> np.ndarray:
    """A stress-like cyclic curve [Pa]: a hardening envelope 4e7 e + 6e8 e^4 on first loading; below the largest
    strain reached so far, the envelope there times exp(-(e_max - e) / 0.03) (a stiff unloading and reloading)."""
    envelope = lambda e: 4e7 * e + 6e8 * e ** 4
    reached = np.maximum.accumulate(strain)
    return envelope(reached) * np.exp(-(reached - strain) / 0.03)


def write_replicates(folder: Path, rng, replicates: int) -> Path:
    """A dataset of ``replicates`` cyclic curves (``selftest.replicate_entry``'s layout, as the benchmark's data)."""
    import tomli_w
    from aerowarp.fit.selftest import correlated_noise, measured, replicate_entry
    from aerowarp.fit.residuals import path_coordinate
    strain = strain_path()
    x = path_coordinate(strain)
    folder.mkdir(parents=True, exist_ok=True)
    test = {"id": "cyclic", "kind": "cyclic_compression", "strain_rate_per_s": 0.0035, "temperature_c": 21.0}
    tests = [replicate_entry(folder, test, r, {"strain": strain, "stress_pa": measured(
        "stress_pa", noise_free_stress(strain) * np.exp(0.15 * rng.normal()), correlated_noise(rng, x, 0.02, 0.03))})
        for r in range(replicates)]
    path = folder / "dataset.toml"
    path.write_text(tomli_w.dumps({"name": "segment calibration", "test": tests}))
    return path


def segment_t(block, working) -> list[float]:
    """Every residual-segment t of ``block``'s replicate mean against the noise-free curve, whitened with
    ``working``'s sigma profile, correlation length and level-shift share."""
    from aerowarp.fit.diagnose import NoiseEstimate, residual_segments
    from aerowarp.fit.log_scale import log_block, log_floor, log_transform
    from aerowarp.fit.residuals import Whitener, mean_deviation_term
    tested = log_block(dataclasses.replace(block, sigma=np.interp(block.x, working.x, working.sigma),
                                           corr_length=working.corr_length, shift_fraction=working.shift_fraction))
    truth = log_transform(noise_free_stress(block.strain), log_floor(block))
    whiten = Whitener([tested])
    noise = NoiseEstimate(whiten, [tested], [mean_deviation_term(tested.replicate_deviations, "replicates")])
    rows = residual_segments([tested], whiten, np.zeros((tested.n, 0)), whiten([tested.measured - truth]), noise)
    return [row["t"] for row in rows]


def main() -> int:
    from aerowarp.fit.compare import load_targets
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=1000, help="independent datasets")
    parser.add_argument("--replicates", type=int, default=10, help="replicate specimens per dataset")
    parser.add_argument("--seed", type=int, default=0, help="random seed")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    ts = {"own": [], "cross-fitted": []}
    with tempfile.TemporaryDirectory(prefix="aerowarp-segments-") as tmp:
        for k in range(args.repeats):
            tested, other = (next(b for t in load_targets(write_replicates(Path(tmp) / f"{k}_{j}", rng, args.replicates))
                                  for b in t.blocks if b.quantity == "stress_pa") for j in range(2))
            ts["own"] += segment_t(tested, tested)
            ts["cross-fitted"] += segment_t(tested, other)
    law = stats.t(args.replicates - 1)
    print(f"{args.repeats} datasets of {args.replicates} Gaussian replicates; Student law at {args.replicates - 1} dof: "
          f"spread {law.std():.3f}, |t| > 3 {2 * law.sf(3.0):.4f}, |t| > 5 {2 * law.sf(5.0):.5f}")
    for name, values in ts.items():
        values = np.abs(np.asarray(values))
        print(f"  {name:13s} {values.size:6d} segment tests  spread {np.sqrt(np.mean(values ** 2)):.3f}  "
              f"|t| > 3 {np.mean(values > 3):.4f}  |t| > 5 {np.mean(values > 5):.5f}  max {values.max():.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
