"""Writes the SYNTHETIC "mystery" dataset of this folder: the hidden-effect model's own simulations with one
effect switched on that the model scene lacks (spoiler below), as a tutorial for compare -> diagnose -> add-effect.

Run from the repository root:  python scenes/data/mystery/make_mystery.py [--workers 2]
It is the hidden-effect benchmark's data maker (aerowarp.fit.selftest.write_dataset): the three tests of its
design (a cyclic compression at the reference rate, a monotonic one at 100x the rate, one at -196 °C), 10
replicate specimens each, every test on its own structure seeds (5000-5009, 5017-5026 and 5034-5043; the model and
its signatures use 1-8), 2 % correlated noise on every
curve (stress, lateral strain, broken-bond fraction), and the specimens' as-made BET surface area (2 % noise).
No acoustic-emission shear-crack column (the benchmark's default since 2026-12-21): it is written as a laboratory
without AE classification would measure. Deterministic: the same files on any CPU.
tests/test_mystery_loop.py checks that the loop in the README finds the effect, and that this script writes
these files.

Spoiler: the hidden effect is HIDDEN below, at the thesis's own magnitude.
"""

from __future__ import annotations

import argparse
from pathlib import Path

HERE = Path(__file__).parent
MODEL_SCENE = HERE.parents[1] / "hidden_effects_ci.toml"
DATA_SEED = 5000
HIDDEN = {"effects.cryogenic_bonds.stiffening": 2.5}   # Fig. 20: E 450 MPa at -196 °C against 128 MPa, 450/128 - 1 = 2.5


def write(folder: Path, workers: int | None = None) -> Path:
    """Simulate the dataset into ``folder`` (dataset.toml and one CSV per specimen); returns the dataset.toml path."""
    from aerowarp.fit import selftest
    from aerowarp.fit.executor import Executor
    from aerowarp.scene import load_scene
    data_scene = load_scene(MODEL_SCENE).with_overrides(HIDDEN)
    with Executor(backend="local" if workers else "serial", workers=workers, progress=False) as executor:
        return selftest.write_dataset(folder, selftest.Case(0, None, 0.0, data_seed=DATA_SEED), data_scene, executor,
                                      observed=selftest.OBSERVED_WITHOUT_SHEAR_CRACKS)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--workers", type=int, default=None, help="worker processes (default: serial)")
    print(write(HERE, parser.parse_args().workers))
