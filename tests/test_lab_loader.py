"""Loader errors: every bad dataset gives a clear InputError naming file, line and field; nothing is written."""

import contextlib
import io
import re
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aerowarp.cli import main
from aerowarp.errors import InputError
from aerowarp.lab import load_dataset

TOML = """name = "fuzz"
[[test]]
id = "c1"
kind = "compression"
strain_rate_per_s = 0.0035
temperature_c = 21
height_m = 0.03
diameter_m = 0.015
curve = "c1.csv"
features = { modulus_pa = [1.2e8, 1.3e8] }
"""
ROWS = [(f"{d:.6g}", f"{p:.6g}") for d, p in zip(np.linspace(0, 3e-3, 8), np.linspace(0, 700, 8))]


def csv_text(header=("displacement_m", "load_n"), rows=ROWS):
    return ",".join(header) + "\n" + "".join(",".join(r) + "\n" for r in rows)


def run(toml: str, csv: str) -> tuple[int, str, Path, bool]:
    """Run `aerowarp lab --out` on the files in a fresh folder (removed afterwards).

    Returns the exit code, stderr, the folder's path and whether the --out file was written.
    """
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        (folder / "dataset.toml").write_text(toml)
        (folder / "c1.csv").write_text(csv)
        out = folder / "report.txt"
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            rc = main(["lab", str(folder / "dataset.toml"), "--out", str(out)])
        return rc, err.getvalue(), folder, out.exists()


def assert_clear_error(rc, message, file: Path, written: bool, field: str, line: int | None = None):
    assert rc == 2, message
    assert "Traceback" not in message
    match = re.search(re.escape(str(file)) + r":(\d+)", message)
    assert match, message
    if line is not None:
        assert int(match.group(1)) == line, message
    assert field in message, message
    assert "Fix:" in message
    assert not written


def test_valid_files_load():
    rc, message, _, written = run(TOML, csv_text())
    assert rc == 0 and written, message


def test_valid_files_give_the_converted_curve(tmp_path):
    (tmp_path / "dataset.toml").write_text(TOML)
    (tmp_path / "c1.csv").write_text(csv_text())
    test = load_dataset(tmp_path / "dataset.toml").tests[0]
    assert test.curve[0][-1] == pytest.approx(3e-3 / 0.03)
    assert test.curve[1][-1] == pytest.approx(700 / (np.pi * 0.015 ** 2 / 4))


CSV_CASES = st.one_of(
    st.tuples(st.just("missing_column"), st.sampled_from(["displacement_m", "load_n"]), st.just(0)),
    st.tuples(st.just("bad_value"), st.sampled_from(["nan", "inf", "-inf", "abc", ""]), st.integers(0, 7)),
    st.tuples(st.just("wrong_suffix"), st.sampled_from(["displacement_mm", "displacement_in", "load_kgf", "load_lbf",
                                                        "load_kn"]), st.just(0)),
    st.tuples(st.just("non_monotonic"), st.just(""), st.integers(1, 6)),
    st.tuples(st.just("empty"), st.sampled_from(["", "\n\n", "# only a comment\n"]), st.just(0)),
    st.tuples(st.just("ragged"), st.just(""), st.integers(0, 7)),
)


@settings(max_examples=50, deadline=None, database=None)
@given(CSV_CASES)
def test_bad_csv_gives_a_located_error(case):
    kind, arg, row = case
    header, rows = ["displacement_m", "load_n"], [list(r) for r in ROWS]
    line, field = None, None
    if kind == "missing_column":
        keep = 1 - header.index(arg)
        header, rows = [header[keep]], [[r[keep]] for r in rows]
        line, field = 1, "header"
    elif kind == "bad_value":
        rows[row][1] = arg
        line, field = row + 2, "load_n"
    elif kind == "wrong_suffix":
        header[0 if arg.startswith("displacement") else 1] = arg
        line, field = 1, arg
    elif kind == "non_monotonic":
        rows[row], rows[row + 1] = rows[row + 1], rows[row]
        line, field = row + 3, "displacement_m"
    elif kind == "ragged":
        rows[row].append("1")
        line, field = row + 2, "values"
    text = arg if kind == "empty" else csv_text(header, rows)
    rc, message, folder, written = run(TOML, text)
    if kind == "empty":
        line, field = 1, "empty"
    assert_clear_error(rc, message, folder / "c1.csv", written, field, line)


TOML_CASES = st.sampled_from([
    ("strain_rate_per_s = 0.0035", 'strain_rate_per_s = "fast"', "strain_rate_per_s", 5),
    ("temperature_c = 21", "temperature_c = true", "temperature_c", 6),
    ("height_m = 0.03", "height_m = [0.03]", "height_m", 7),
    ("diameter_m = 0.015", "diameter_m = { d = 1 }", "diameter_m", 8),
    ("height_m = 0.03", "height_m = -0.03", "height_m", 7),
    ("height_m = 0.03", "height_mm = 30", "height_mm", 7),
    ("temperature_c = 21", "temperature_k = 294", "temperature_k", 6),
    ("temperature_c = 21", "temperature_c = 21\nmeasured_after_unloading = 1", "measured_after_unloading", 7),
    ('id = "c1"', "id = 1", "id", 3),
    ('kind = "compression"', 'kind = "tension"', "kind", 4),
    ('kind = "compression"', "kind = 2", "kind", 4),
    ('curve = "c1.csv"', "curve = 5", "curve", 9),
    ('curve = "c1.csv"', 'curve = "missing.csv"', "curve", 9),
    ("modulus_pa = [1.2e8, 1.3e8]", 'modulus_pa = "high"', "modulus_pa", 10),
    ("modulus_pa = [1.2e8, 1.3e8]", 'modulus_pa = [1.2e8, "x"]', "modulus_pa", 10),
    ("modulus_pa = [1.2e8, 1.3e8]", "modulus_mpa = [120, 130]", "modulus_mpa", 10),
    ("modulus_pa = [1.2e8, 1.3e8]", "modulus_pa = { mean = 1e8, std = -1 }", "modulus_pa.std", 10),
    ("height_m = 0.03\n", "", "height_m", 8),
    ('name = "fuzz"', 'name = "fuzz', "TOML", 1),
    ("[[test]]", "[[test]", "TOML", 2),
])


@settings(max_examples=50, deadline=None, database=None)
@given(TOML_CASES)
def test_bad_toml_gives_a_located_error(case):
    old, new, field, line = case
    assert old in TOML
    rc, message, folder, written = run(TOML.replace(old, new, 1), csv_text())
    assert_clear_error(rc, message, folder / "dataset.toml", written, field, line)


def test_api_raises_input_error_not_a_traceback(tmp_path):
    (tmp_path / "dataset.toml").write_text('name = "x"\n[[test]]\nid = "a"\nkind = "flexure"\n'
                                           'curve = "c1.csv"\nwidth_m = 0.01\n')
    (tmp_path / "c1.csv").write_text(csv_text())
    with pytest.raises(InputError) as error:
        load_dataset(tmp_path / "dataset.toml")
    assert "thickness_m" in str(error.value) and ":5" in str(error.value)


def _observable_dataset(folder: Path, kind: str, fraction_end: float, shear_end: float = 0.25) -> Path:
    strain = np.linspace(0.0, 0.3, 6).tolist()
    rows = "".join(f"{e!r},{1e8 * e!r},{0.2 * e!r},{fraction_end * e / 0.3!r},{shear_end * e / 0.3!r}\n" for e in strain)
    (folder / "c.csv").write_text("strain,stress_pa,lateral_strain,broken_bond_fraction,shear_broken_bond_fraction\n" + rows)
    extra = 'span_m = 0.05\nwidth_m = 0.01\nthickness_m = 0.005\n' if kind == "flexure" else ""
    (folder / "dataset.toml").write_text(f'name = "obs"\n[[test]]\nid = "c"\nkind = "{kind}"\n{extra}curve = "c.csv"\n')
    return folder / "dataset.toml"


def test_curve_observables_are_read_beside_the_stress(tmp_path):
    test = load_dataset(_observable_dataset(tmp_path, "compression", 0.4)).tests[0]
    assert set(test.observables) == {"lateral_strain", "broken_bond_fraction", "shear_broken_bond_fraction"}
    assert test.observables["lateral_strain"][-1] == pytest.approx(0.06)
    assert test.observables["broken_bond_fraction"][-1] == pytest.approx(0.4)
    assert test.observables["shear_broken_bond_fraction"][-1] == pytest.approx(0.25)


@pytest.mark.parametrize("kind,fraction_end,shear_end,field", [("compression", 1.5, 0.25, "broken_bond_fraction"),
                                                               ("compression", 0.4, -0.1, "shear_broken_bond_fraction"),
                                                               ("flexure", 0.4, 0.25, "lateral_strain")])
def test_bad_curve_observables_name_the_column(tmp_path, kind, fraction_end, shear_end, field):
    with pytest.raises(InputError) as error:
        load_dataset(_observable_dataset(tmp_path, kind, fraction_end, shear_end))
    assert error.value.field == field and "c.csv" in str(error.value)
