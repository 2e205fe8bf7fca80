"""aerowarp against YADE on the same packing, the same number of steps, one thread each.

    python benchmarks/bench_vs_yade.py --packing p2400.npz [--steps 20000] [--repeats 3]

YADE runs the peer script (``/work/shared/peers/yade/compress.py``, ``yade -n -x -j1``: bonded
CohFrictMat, Cundall damping 0.7, platens at 10 m/s) and reports its loop wall time; aerowarp runs
the same packing with the same kn, ks, friction, damping, platen speed and YADE's dt, through the
full run loop (logging, break and detachment tracking). Both exclude start-up and bond creation.
Prints a Markdown table with the medians and the ratio.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import tempfile
from pathlib import Path

import warp as wp

from aerowarp.api import prepare
from aerowarp.structure import load_structure
from aerowarp.protocols.compression import UniaxialCompression
from aerowarp.protocols.run import run_protocol
from aerowarp.scene import parse_scene

PEER = Path("/work/shared/peers/yade/compress.py")
VELOCITY = 10.0   # [m/s] each platen, as in the peer README's table


def run_yade(packing: str, steps: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "yade.json"
        subprocess.run(["yade", "-n", "-x", "-j1", str(PEER), "--packing", packing, "--steps-max", str(steps),
                        "--kn", "135", "--ks", "130", "--bond-strength", "190e6", "--velocity", str(VELOCITY),
                        "--quiet", "--json-out", str(out), "--csv", str(Path(tmp) / "c.csv")],
                       check=True, capture_output=True, text=True)
        return json.loads(out.read_text())


def run_aerowarp(packing: str, steps: int, dt: float) -> dict:
    structure = load_structure(packing)
    table = {"structure": {}, "material": {"kn_n_per_m": 135.0, "ks_n_per_m": 130.0, "friction": 0.6, "damping": 0.7,
                                           "bond_radius_ratio": 1.0, "timestep_s": dt},
             "protocol": {"platen_speed_m_s": VELOCITY, "ramp_strain": 0.0}}
    scene = parse_scene(table, "bench_vs_yade")
    model, state, solver = prepare(scene, structure, "cpu")
    target = 2 * VELOCITY * dt * (steps - 0.5) / model.specimen.height_m
    run = run_protocol(solver, UniaxialCompression(target, VELOCITY), log_rows=200)
    return {"steps": run.steps, "wall_s": run.seconds, "particle_steps_per_s": model.n * run.steps / run.seconds,
            "final_strain": float(run.curve["strain"][-1]), "peak_stress_pa": float(run.curve["stress_pa"].max()),
            "bonds0": len(model.specimen.bonds)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--packing", required=True)
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    wp.config.quiet = True
    wp.init()
    yade, ours = [], []
    for _ in range(args.repeats):        # interleaved, so that both see the same machine load
        yade.append(run_yade(args.packing, args.steps))
        ours.append(run_aerowarp(args.packing, args.steps, yade[-1]["dt"]))
    y = statistics.median(r["particle_steps_per_s"] for r in yade)
    a = statistics.median(r["particle_steps_per_s"] for r in ours)
    y_all = ", ".join(f"{r['particle_steps_per_s']:.3g}" for r in yade)
    a_all = ", ".join(f"{r['particle_steps_per_s']:.3g}" for r in ours)
    print("| code | N | bonds | steps | dt [s] | particle-steps/s (median) | repeats | final strain | peak stress [Pa] |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    print(f"| YADE {yade[0]['yade']} -j1 | {yade[0]['n']} | {yade[0]['bonds0']} | {yade[0]['steps']} | {yade[0]['dt']:.3g} | {y:.3g} | "
          f"{y_all} | {yade[0]['final_strain']:.4f} | {yade[0]['peak_stress_pa']:.3g} |")
    print(f"| aerowarp (warp CPU) | {yade[0]['n']} | {ours[0]['bonds0']} | {ours[0]['steps']} | {yade[0]['dt']:.3g} | {a:.3g} | "
          f"{a_all} | {ours[0]['final_strain']:.4f} | {ours[0]['peak_stress_pa']:.3g} |")
    print(f"\nratio aerowarp / YADE (medians): {a / y:.2f}")


if __name__ == "__main__":
    main()
