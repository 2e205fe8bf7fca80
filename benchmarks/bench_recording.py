"""What recording costs: the same run with the null recorder, with the rerun recorder at several
``--record-every`` K, and with the 40 %/77 % snapshots. Medians of repeated runs and the ratio to
the null run. The run is the thesis scene made small (600 balls) with weak bonds so that events
are many (every break and detachment is logged, whatever K).

    python benchmarks/bench_recording.py [--repeats 5] [--particles 600]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import warp as wp

from aerowarp.api import simulate
from aerowarp.record import NullRecorder
from aerowarp.record.rerun_recorder import RerunRecorder
from aerowarp.record.snapshots import SnapshotRecorder
from aerowarp.scene import load_scene
from aerowarp.structure.dlca import generate_dlca

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "thesis_compression.toml"


def timed(scene, structure, make_recorders, repeats: int) -> tuple[float, dict]:
    seconds = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as folder:
            recorders = make_recorders(Path(folder))
            started = time.perf_counter()
            result = simulate(scene, structure, recorders)
            seconds.append(time.perf_counter() - started)
    return statistics.median(seconds), result.summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--particles", type=int, default=600)
    args = parser.parse_args()
    wp.config.quiet = True
    side = 1e-7 * (args.particles / 2400) ** (1 / 3)
    scene = load_scene(SCENE, {"structure.particles": args.particles, "structure.box_m": [side, side, 2 * side],
                               "material.bond_strength_scale": 0.01, "protocol.log_rows": 200})
    structure = generate_dlca(scene.structure)
    cases = {
        "null recorder": lambda d: [NullRecorder()],
        "rerun, K = 500": lambda d: [RerunRecorder(d / "r.rrd", every_steps=500)],
        "rerun, K = 100 (default)": lambda d: [RerunRecorder(d / "r.rrd", every_steps=100)],
        "rerun, K = 20": lambda d: [RerunRecorder(d / "r.rrd", every_steps=20)],
        "snapshots 0.40, 0.77": lambda d: [SnapshotRecorder(d, (0.40, 0.77))],
    }
    timed(scene, structure, cases["null recorder"], 1)  # warm the kernel cache
    base = None
    print(f"| case | median run time [s] | ratio to null | ({args.repeats} runs each)")
    print("|---|---|---|")
    for name, make in cases.items():
        median, summary = timed(scene, structure, make, args.repeats)
        base = base or median
        print(f"| {name} | {median:.3f} | {median / base:.3f} |")
    print(f"\n{summary['n']} balls, {summary['steps']} steps, {summary['bonds_broken']} bond breaks, "
          f"{summary['detachments']} detachments")


if __name__ == "__main__":
    main()
