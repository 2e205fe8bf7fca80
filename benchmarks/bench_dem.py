"""DEM throughput: particle-steps per second at N ~ 2.4k, 24k, 240k (one CPU thread), and the
thesis compression (2400 particles to 77 %) wall time. Prints a Markdown table; medians of repeats.

    python benchmarks/bench_dem.py --packing p2400.npz [--repeats 3] [--sizes 1,10,100] [--thesis]

``--packing``: a YADE-peer packing (``/work/shared/peers/yade/make_packing.py --n 2400``). Larger N
are made by tiling it laterally (kx x ky copies side by side, bonds only inside each copy), so that
the particle density and the bond/contact structure per particle stay the same.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import warp as wp

from aerowarp.structure import load_structure
from aerowarp.dem.model import Model
from aerowarp.dem.params import Material
from aerowarp.dem.solver import Solver
from aerowarp.dem.specimen import build_specimen, make_specimen
from aerowarp.dem.state import State

wp.config.quiet = True


def tiled_specimen(structure, material, copies: int):
    """``copies`` (1, 10 or 100) lateral copies of the packing's specimen."""
    base = build_specimen(structure, material)
    kx = {1: 1, 10: 5, 100: 10}[copies]
    ky = copies // kx
    box = base.box
    positions, bonds, dist = [], [], []
    for ix in range(kx):
        for iy in range(ky):
            offset = np.array([ix * box[0], iy * box[1], 0.0])
            bonds.append(base.bonds + len(positions) * base.n)
            positions.append(base.positions + offset)
            dist.append(base.bond_distance)
    return make_specimen(np.vstack(positions), np.tile(base.radii, copies), np.vstack(bonds),
                         box=(kx * box[0], ky * box[1], box[2]), bond_distance=np.concatenate(dist))


def throughput(spec, material, steps: int, device) -> float:
    """particle-steps/s of ``steps`` steps at 10 m/s platens, after a 200-step warm-up."""
    model = Model.build(spec, material, device)
    solver = Solver(model, State.from_model(model))
    solver.platens.set_velocity(10.0, -10.0)
    solver.run(200)
    wp.synchronize_device(device)
    start = time.perf_counter()
    solver.run(steps)
    wp.synchronize_device(device)
    return spec.n * steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packing", required=True)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--sizes", default="1,10,100", help="tiling factors (N = factor x packing size)")
    parser.add_argument("--steps", default="4000,1000,200", help="steps per size")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--thesis", action="store_true", help="also time the thesis scene (to 77 %%) on the packing")
    args = parser.parse_args()
    wp.init()
    structure = load_structure(args.packing)
    material = Material(kn_n_per_m=135.0, ks_n_per_m=130.0, bond_radius_ratio=1.0)
    print("| N | bonds | steps | particle-steps/s (median) | all repeats | ns per particle-step |")
    print("| --- | --- | --- | --- | --- | --- |")
    for copies, steps in zip((int(s) for s in args.sizes.split(",")), (int(s) for s in args.steps.split(","))):
        spec = tiled_specimen(structure, material, copies)
        rates = [throughput(spec, material, steps, args.device) for _ in range(args.repeats)]
        median = statistics.median(rates)
        print(f"| {spec.n} | {len(spec.bonds)} | {steps} | {median:.3g} | {', '.join(f'{r:.3g}' for r in rates)} | "
              f"{1e9 / median:.0f} |", flush=True)
    if args.thesis:
        from aerowarp.api import simulate
        from aerowarp.scene import load_scene

        scene = load_scene("scenes/thesis_compression.toml")
        times = []
        for _ in range(args.repeats):
            result = simulate(scene, structure, device=args.device)
            times.append(result.summary["seconds"])
        s = result.summary
        print(f"\nthesis scene on the packing (N={s['n']}, {s['steps']} steps to 77 %): median {statistics.median(times):.1f} s "
              f"(repeats {', '.join(f'{t:.1f}' for t in times)}), {s['particle_steps_per_s']:.3g} particle-steps/s")


if __name__ == "__main__":
    main()
