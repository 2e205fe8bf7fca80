"""Writes the SYNTHETIC example curves of this folder from known laws (not thesis data, not measured).

Run from the repository root:  python scenes/data/example_user/make_example.py
The laws and their parameters are below; tests/test_lab_example.py checks that ``aerowarp lab`` gives them back.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

HERE = Path(__file__).parent

# Compression: a cylinder, bilinear-then-densifying stress-strain law, failure (load drop) at 0.75 strain.
HEIGHT_M, DIAMETER_M = 0.030, 0.015
COMPLIANCE_M_PER_N = 2.0e-7          # machine compliance added to the crosshead displacement
MODULUS_PA = 120.0e6                 # linear up to YIELD_STRAIN
YIELD_STRAIN = 0.04
HARDENING_PA = 10.0e6                # plateau slope after yield
DENSIFICATION_PA = 150.0e6           # cubic densification term
FAILURE_STRAIN = 0.75

# Flexure: a rectangular beam under three-point bending, linear to failure (thesis Eq. 5 inverted).
WIDTH_M, THICKNESS_M, SPAN_M, POISSON = 0.010, 0.008, 0.050, 0.20
FLEX_MODULUS_PA = 170.0e6
FLEX_FAILURE_LOAD_N = 100.0
FLEX_COMPLIANCE_M_PER_N = 1.0e-7


def compression_stress(strain):
    """The synthetic law σ(ε) [Pa] for ε [1] up to failure."""
    e = np.asarray(strain, dtype=float)
    elastic = MODULUS_PA * np.minimum(e, YIELD_STRAIN)
    plastic = HARDENING_PA * np.clip(e - YIELD_STRAIN, 0.0, None)
    dense = DENSIFICATION_PA * (np.clip(e - 0.4, 0.0, None) / (FAILURE_STRAIN - 0.4)) ** 3
    return elastic + plastic + dense


def write_compression(path: Path) -> None:
    strain = np.concatenate([np.linspace(0.0, FAILURE_STRAIN, 751), [0.752, 0.755, 0.76]])
    stress = compression_stress(strain)
    stress[-3:] = stress[750] * np.array([0.5, 0.2, 0.05])   # the specimen shatters after its peak
    area = np.pi * DIAMETER_M ** 2 / 4.0
    load = stress * area
    crosshead = strain * HEIGHT_M + COMPLIANCE_M_PER_N * load
    # after the load drop the frame springs back, so enforce a monotonic crosshead record
    crosshead = np.maximum.accumulate(crosshead)
    _write(path, "displacement_m,load_n", np.column_stack([crosshead, load]),
           "SYNTHETIC compression record from make_example.py (E = 120 MPa to 4 % strain, failure at 0.75)")


def write_flexure(path: Path) -> None:
    i = WIDTH_M * THICKNESS_M ** 3 / 12.0
    correction = 1.0 + 48.0 * (1.0 + POISSON) / 5.0 * (THICKNESS_M / SPAN_M) ** 2
    load = np.linspace(0.0, FLEX_FAILURE_LOAD_N, 201)
    deflection = load * SPAN_M ** 3 * correction / (48.0 * FLEX_MODULUS_PA * i)
    crosshead = deflection + FLEX_COMPLIANCE_M_PER_N * load
    load = np.append(load, [2.0])                      # brittle fracture
    crosshead = np.append(crosshead, crosshead[-1] + 1e-5)
    _write(path, "displacement_m,load_n", np.column_stack([crosshead, load]),
           "SYNTHETIC three-point bending record from make_example.py (E = 170 MPa by Eq. 5, P_f = 100 N)")


def write_cyclic(path: Path) -> None:
    """Load on the virgin law, unload linearly with MODULUS_PA to zero stress, reload along that line."""
    strains, stresses = [np.zeros(1)], [np.zeros(1)]
    permanent = 0.0
    for peak in (0.03, 0.20, 0.45):
        reload = np.linspace(permanent, peak, 200)[1:]
        line = MODULUS_PA * (reload - permanent)
        virgin = compression_stress(reload)
        strains.append(reload)
        stresses.append(np.minimum(line, virgin))
        top = compression_stress(peak)
        permanent = peak - top / MODULUS_PA
        unload = np.linspace(peak, permanent, 100)[1:]
        strains.append(unload)
        stresses.append(MODULUS_PA * (unload - permanent))
    _write(path, "strain,stress_pa", np.column_stack([np.concatenate(strains), np.concatenate(stresses)]),
           "SYNTHETIC loading-unloading record from make_example.py (three cycles, peaks 0.03, 0.20, 0.45)")


def _write(path: Path, header: str, data: np.ndarray, comment: str) -> None:
    with open(path, "w", encoding="utf-8") as f:
        f.write(f"# {comment}. Not measured data.\n{header}\n")
        for row in data:
            f.write(",".join(f"{v:.10g}" for v in row) + "\n")


if __name__ == "__main__":
    write_compression(HERE / "compression_c1.csv")
    write_flexure(HERE / "flexure_f1.csv")
    write_cyclic(HERE / "cyclic_k1.csv")
