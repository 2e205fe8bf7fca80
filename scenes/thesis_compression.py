"""The thesis's compression experiment (§6.3, Table 7) built through the public API, without TOML.

    python scenes/thesis_compression.py --out results/thesis_py          # 2400 particles, to 77 %
    python scenes/thesis_compression.py --out /tmp/small --small          # 300 particles, seconds

It makes the same scene as ``scenes/thesis_compression.toml`` (see the comments there for how
Table 7 is read), runs it with :func:`aerowarp.api.simulate` and writes the result folder.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from aerowarp.api import simulate
from aerowarp.outputs import atomic_dir
from aerowarp.scene import parse_scene

SCENE = {
    "name": "thesis_compression_py",
    "structure": {"particles": 2400, "box_m": [1.0e-7, 1.0e-7, 2.0e-7], "radius_mean_m": 3.75e-9,
                  "radius_std_m": 1.25e-9, "radius_min_m": 0.5e-9, "mobility_exponent": -0.55,
                  "step_length_m": 3.0e-9, "seed": 1, "stop": "one_cluster", "contact_gap_fraction": 0.01},
    "material": {"density_kg_m3": 480.0, "kn_n_per_m": 135.0, "ks_n_per_m": 130.0, "friction": 0.6,
                 "bond_model": "parallel", "bond_kn_pa_per_m": 1.82e15, "bond_ks_pa_per_m": 1.82e15,
                 "bond_radius_m": 3.5e-8, "bond_tensile_strength_pa": 190e6, "bond_shear_strength_pa": 190e6,
                 "wall_kn_n_per_m": 1.0e10, "wall_ks_n_per_m": 1.0e10, "wall_friction": 0.6, "damping": 0.7,
                 "mass_scaling": True},
    "protocol": {"kind": "compression", "target_strain": 0.77, "platen_speed_m_s": 10.0,
                 "strain_rate_per_s": 0.0035, "temperature_c": 21.0},
}
SMALL = {"particles": 300, "box_m": [5.0e-8, 5.0e-8, 1.0e-7]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="result folder to write")
    parser.add_argument("--small", action="store_true", help="300 particles and faster platens (a CI-sized check)")
    parser.add_argument("--device", default=None, help="warp device (cpu, cuda:0)")
    parser.add_argument("--overwrite", action="store_true")
    args = parser.parse_args(argv)
    table = {key: dict(value) if isinstance(value, dict) else value for key, value in SCENE.items()}
    if args.small:
        table["structure"].update(SMALL)
        table["protocol"]["platen_speed_m_s"] = 50.0
    scene = parse_scene(table, "scenes/thesis_compression.py")
    with atomic_dir(args.out, args.overwrite) as folder:
        result = simulate(scene, progress=True, device=args.device)
        result.write(folder)
    s = result.summary
    print(f"E = {s['modulus_pa'] / 1e6:.1f} MPa, stress at 40 % = {s['stress_at_40_pa'] / 1e6:.1f} MPa, "
          f"at 77 % = {s['stress_at_77_pa'] / 1e6:.1f} MPa, bonds broken {s['bonds_broken']} of {s['bonds_initial']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
