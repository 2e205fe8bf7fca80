"""The quasi-static check: the inertial number I = rate d sqrt(rho / sigma) of a loading (GDR MiDi 2004),
its medians on the first loading, and the warning `aerowarp run` prints when I >= 1e-3."""

import math
from pathlib import Path

import numpy as np
import pytest

from aerowarp.cli import main
from aerowarp.protocols.quasi_static import (QUASI_STATIC_LIMIT, inertial_number, loading_inertial_numbers,
                                             quasi_static_warning)
from aerowarp.result import read_result


def test_inertial_number_by_hand():
    # 1e8 /s * 1e-8 m * sqrt(400 kg/m^3 / 4e6 Pa) = 1 * 1e-2
    assert inertial_number(1e8, 1e-8, 400.0, 4e6) == pytest.approx(1e-2, rel=1e-12)
    assert inertial_number(1e8, 1e-8, 400.0, -4e6) == pytest.approx(1e-2, rel=1e-12)   # compression sign-free
    assert math.isinf(float(inertial_number(1e8, 1e-8, 400.0, 0.0)))


def test_medians_use_the_first_loading_past_the_ramp():
    strain = np.array([0.0, 0.001, 0.02, 0.04, 0.1, 0.2, 0.1, 0.3])     # ramp 0.005: the first two rows are skipped
    stress = np.array([1.0, 1.0, 4e6, 4e6, 1e6, 1e6, 1e-3, 1e-3])       # the unloading and reloading rows (1e-3 Pa) are skipped
    found = loading_inertial_numbers(strain, stress, 1e8, 1e-8, 400.0, ramp_strain=0.005, elastic_strain=0.04)
    assert found["inertial_number_elastic"] == pytest.approx(1e-2)
    assert found["inertial_number_median"] == pytest.approx(np.median([1e-2, 1e-2, 2e-2, 2e-2]))


def test_warning_names_the_fix_only_above_the_limit():
    calm = {"inertial_number_elastic": 0.5 * QUASI_STATIC_LIMIT, "inertial_number_median": 0.1 * QUASI_STATIC_LIMIT}
    assert quasi_static_warning(calm) is None
    text = quasi_static_warning(calm | {"inertial_number_elastic": 0.04})
    assert "0.04" in text and "platen_speed_m_s" in text and "rate_convergence" in text


def test_a_faster_platen_has_a_larger_inertial_number_and_run_warns(tmp_path, capsys):
    scene = tmp_path / "tiny.toml"
    base = Path("scenes/thesis_compression.toml").resolve().as_posix()
    scene.write_text(f'base = "{base}"\n[structure]\nparticles = 120\nbox_m = [5e-8, 5e-8, 6e-8]\n'
                     '[protocol]\ntarget_strain = 0.1\nlog_rows = 60\n')
    found = {}
    for speed in (5.0, 50.0):
        out = tmp_path / f"v{speed:g}"
        assert main(["run", str(scene), "--speed", str(speed), "--out", str(out), "--quiet"]) == 0
        summary = read_result(out).summary
        found[speed] = summary["inertial_number_median"]
        assert summary["quasi_static"] is False                      # this tiny tree network is floppy at any affordable speed
    # I = rate d sqrt(rho / sigma) grows with the speed, but slowly: an inertial stress grows like rho v^2 too
    assert found[50.0] > found[5.0] >= QUASI_STATIC_LIMIT
    assert "not quasi-static" in capsys.readouterr().err
