"""What the surface-area observable costs: one measurement (aerowarp.structure.surface.specific_surface_area,
48 points per sphere, N2 probe) on the thesis DLCA structure at several sizes, median of repeats, and the
whole thesis run with ``surface_area_rows`` 0 against its default 20.

    python benchmarks/bench_surface.py [--repeats 5] [--sizes 300,2400] [--runs 3]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from aerowarp.api import scene_protocol, simulate
from aerowarp.scene import load_scene
from aerowarp.structure.dlca import generate_dlca
from aerowarp.structure.surface import specific_surface_area

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "thesis_compression.toml"


def median_seconds(function, repeats: int) -> float:
    seconds = []
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        seconds.append(time.perf_counter() - started)
    return statistics.median(seconds)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--sizes", default="300,2400", help="particle counts of the structure (box scaled, same solid fraction)")
    parser.add_argument("--runs", type=int, default=3, help="repeats of the whole thesis-scene run, with and without (0: skip)")
    args = parser.parse_args()
    base = load_scene(SCENE)
    print(f"{'particles':>10s} {'ms per measurement':>20s} {'m^2/g':>8s}")
    for n in (int(s) for s in args.sizes.split(",")):
        factor = (n / base.structure.particles) ** (1.0 / 3.0)
        scene = base.with_overrides({"structure.particles": n, "structure.box_m": [x * factor for x in base.structure.box_m]})
        structure = generate_dlca(scene.structure, "cpu")
        measure = lambda: specific_surface_area(structure.positions, structure.radii, 2200.0, box=structure.box,  # noqa: E731
                                                periodic=structure.periodic)
        print(f"{n:10d} {1e3 * median_seconds(measure, args.repeats):20.1f} {measure() / 1e3:8.1f}")
    if args.runs:
        structure = generate_dlca(base.structure, "cpu")
        off = median_seconds(lambda: simulate(base.with_overrides({"protocol.surface_area_rows": 0}), structure), args.runs)
        on = median_seconds(lambda: simulate(base, structure), args.runs)
        print(f"thesis scene ({base.structure.particles} balls, to 77 %): {off:.1f} s without, {on:.1f} s with "
              f"{scene_protocol(base).surface_area_rows} surface rows (x{on / off:.3f}; medians of {args.runs})")


if __name__ == "__main__":
    main()
