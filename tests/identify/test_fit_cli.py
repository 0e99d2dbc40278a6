"""``rigdyn fit``: bad input is one line and exit 2 with nothing written; the packaged records give the truth,
the thesis tables give the project's and the thesis' numbers; every snippet is one ``rigdyn run`` takes."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner, Result

from rigdyn.cli import cli
from rigdyn.config import load_toml
from rigdyn.drillstring.presets import TABLE_3_1, TABLE_3_2, load_table, table_3_3_laws
from rigdyn.drillstring.torque import TorqueLaw, fit_torque_law_by_wob, slip_torque
from rigdyn.scenarios import registry

RECORDS = Path(str(resources.files("rigdyn.data") / "records"))
RPM = np.pi / 30


def fit(*args: str) -> Result:
    return CliRunner().invoke(cli, ["fit", *args], catch_exceptions=False)


def truth_of(path: Path) -> dict[str, float]:
    """The ``# truth: a = 1, b[2.10 kN] = 2`` line of a synthetic record."""
    line = next(line for line in path.read_text().splitlines() if line.startswith("# truth:"))
    pairs = [item.split(" = ") for item in line[len("# truth:"):].split(", ")]
    return {name.strip(): float(value) for name, value in pairs}


def estimates(out: Path, kind: str) -> dict:
    return json.loads((out / f"{kind}.json").read_text())["estimates"]


def assert_refused(result: Result, out: Path, *needles: str) -> None:
    assert result.exit_code == 2, result.output
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("rigdyn: error: "), result.stderr
    assert "Traceback" not in result.output
    for needle in needles:
        assert needle in lines[0], lines[0]
    assert not out.exists()  # nothing written, not even the folder


# --- bad input -----------------------------------------------------------------------------------

def run_up_csv(tmp_path: Path, rows: str, header: str = "time [s],motor_speed [rad/s],command [%]") -> Path:
    path = tmp_path / "run_up.csv"
    path.write_text(f"# a record\n{header}\n{rows}", encoding="utf-8")
    return path


def good_rows(n: int = 40) -> str:
    t = np.arange(n) * 0.1
    w = 2.5 * (1 - np.exp(-t / 1.2))
    return "".join(f"{a:.2f},{b:.6f},-1.327\n" for a, b in zip(t, w))


@pytest.mark.parametrize("case, needles", [
    ("missing column", ("run_up.csv: column motor_speed: got 'missing'",)),
    ("unknown unit", ("column motor_speed [unit]: got 'rad/fortnight'",)),
    ("wrong unit", ("column motor_speed: got 'N m'; allowed: a unit of an angular speed",)),
    ("no unit", ("column 'motor_speed': got 'no unit'",)),
    ("non-monotone time", ("column time: sample 3: got '0.05 s (goes back)'",)),
    ("duplicated time", ("column time: sample 2: got '0 s (repeats)'",)),
    ("NaN", ("line 5: column motor_speed: got 'nan'",)),
    ("too few points", ("got '5 samples'; allowed: at least 8",)),
    ("window too long", ("--window: got '0 to 100 s'", "runs from 0 to 3.9 s")),
])
def test_bad_motor_records_are_one_line_and_exit_2(tmp_path, case, needles):
    rows = good_rows()
    header = "time [s],motor_speed [rad/s],command [%]"
    args: list[str] = []
    if case == "missing column":
        header = "time [s],speed_of_motor [rad/s],command [%]"
    elif case == "unknown unit":
        header = "time [s],motor_speed [rad/fortnight],command [%]"
    elif case == "wrong unit":
        header = "time [s],motor_speed [N m],command [%]"
    elif case == "no unit":
        header = "time [s],motor_speed,command [%]"
    elif case == "non-monotone time":
        rows = "0,0,-1\n0.1,0.1,-1\n0.05,0.2,-1\n" + rows
    elif case == "duplicated time":
        rows = "0,0,-1\n0,0.1,-1\n" + good_rows()[len("0.00,0.000000,-1.327\n"):]
    elif case == "NaN":
        lines = rows.splitlines()
        lines[2] = "0.20,nan,-1.327"
        rows = "\n".join(lines) + "\n"
    elif case == "too few points":
        rows = good_rows(5)
    elif case == "window too long":
        args = ["--window", "0", "100"]
    path = run_up_csv(tmp_path, rows, header)
    out = tmp_path / "out"
    assert_refused(fit("motor", str(path), "--out", str(out), *args), out, *needles)


def test_a_rank_deficient_fit_names_the_parameters_the_data_do_not_determine(tmp_path):
    """Table 3.2's 2.82 kN level decays within its first speed: only (lambda_s - lambda_k) / lambda_d^3 shows."""
    out = tmp_path / "out"
    result = fit("torque-law", str(RECORDS / "table_3_2_torque_law.csv"), "--law-speed-unit", "rpm", "--out", str(out))
    assert_refused(result, out, "level 2.82 kN", "do not determine lambda_s, lambda_d", "rank-deficient",
                   "--constant-friction", "--levels")


def test_a_fit_that_does_not_converge_says_what_to_try(tmp_path, monkeypatch):
    import scipy.optimize  # the fit imports least_squares from it when it runs

    original = scipy.optimize.least_squares
    monkeypatch.setattr(scipy.optimize, "least_squares", lambda *a, **k: original(*a, **{**k, "max_nfev": 1}))
    out = tmp_path / "out"
    result = fit("free-decay", str(RECORDS / "synthetic_free_decay_low.csv"), "--inertia", "1.13", "--out", str(out))
    assert_refused(result, out, "the free-decay fit did not converge", "evaluations", "try", "--window")


@pytest.mark.parametrize("args, needles", [
    (["torque-law", "table_3_1_torque_law.csv"], ("Missing option '--law-speed-unit'",)),
    (["torque-law", "table_3_1_torque_law.csv", "--law-speed-unit", "rpm", "--levels", "9.9"],
     ("--levels: got '9.9'", "3.79, 4.89")),
    (["torque-law", "table_3_1_torque_law.csv", "--law-speed-unit", "rpm", "--tob-sigma", "-1"], ("tob_sigma",)),
    (["motor", "synthetic_motor_run_up_low.csv", "synthetic_motor_run_up_high.csv"], ("got 2 files; allowed: 1",)),
    (["free-decay", "synthetic_free_decay_low.csv"], ("--inertia/--mass: got 'neither'",)),
    (["free-decay", "synthetic_free_decay_low.csv", "--inertia", "1", "--mass", "2"], ("got 'both'",)),
    (["motor", "table_4_1_motor_torque.csv"], ("table_4_1_motor_torque.csv: got 'no time column'",)),
    (["motor-torque", "synthetic_motor_run_up_low.csv"], ("got 'a time series'",)),
    (["delay", "synthetic_motor_run_up_low.csv"], ("column response: got 'missing'",)),
    (["torque-law", "synthetic_delay_low.csv", "--law-speed-unit", "rpm"], ("got 'a time series'",)),
])
def test_bad_arguments_are_one_line_and_exit_2(tmp_path, args, needles):
    kind, *rest = args
    rest = [str(RECORDS / a) if a.endswith(".csv") else a for a in rest]
    out = tmp_path / "out"
    assert_refused(fit(kind, *rest, "--out", str(out)), out, *needles)


def test_trajectory_says_in_one_line_when_it_is_unavailable(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "rigdyn.identify.trajectory", None)  # as if the module were absent
    out = tmp_path / "out"
    result = fit("trajectory", str(RECORDS / "synthetic_motor_run_up_low.csv"), "--out", str(out))
    assert_refused(result, out, "fit trajectory: unavailable")


# --- the synthetic records: the truth within 3 standard errors at two noise levels ------------------

KINDS = {  # kind -> (record stem, extra arguments, truth name -> estimate name and scale)
    "torque-law": ("synthetic_torque_law", ["--law-speed-unit", "rpm"], {}),
    "motor": ("synthetic_motor_run_up", [], {"motor_torque_nm": None}),
    "free-decay": ("synthetic_free_decay", ["--inertia", "1.13"], {"inertia_kgm2": None}),
    "delay": ("synthetic_delay", [], {"offset_percent": ("offset", 0.01)}),
}


@pytest.mark.parametrize("level", ["low", "high"])
@pytest.mark.parametrize("kind", list(KINDS))
def test_synthetic_records_give_the_truth_within_three_standard_errors(tmp_path, kind, level):
    stem, extra, rename = KINDS[kind]
    path = RECORDS / f"{stem}_{level}.csv"
    out = tmp_path / "out"
    result = fit(kind, str(path), *extra, "--out", str(out))
    assert result.exit_code == 0, result.output
    found = estimates(out, kind)
    checked = 0
    for name, truth in truth_of(path).items():
        target = rename.get(name, (name, 1.0))
        if target is None:
            continue
        key, scale = target
        e = found[key]
        assert abs(e["value"] - scale * truth) <= 3 * e["stderr"], (key, e, scale * truth)
        assert e["relative_stderr"] < 0.5  # and the record is informative about it
        checked += 1
    assert checked >= 2
    for suffix in (".json", ".nc", ".png", ".toml"):
        assert (out / f"{kind}{suffix}").stat().st_size > 0
    data = json.loads((out / f"{kind}.json").read_text())
    assert data["identified"] and data["warnings"] == []
    assert data["provenance"]["inputs"][0]["sha256"] == __import__("hashlib").sha256(path.read_bytes()).hexdigest()
    assert data["provenance"]["rigdyn_version"] and data["provenance"]["date"]
    n = len(data["names"])
    assert np.array(data["covariance"], dtype=float).shape == (n, n)
    with xr.open_dataset(out / f"{kind}.nc", engine="h5netcdf") as ds:
        assert all("units" in v.attrs for v in ds.variables.values())
        assert ds.attrs["kind"] == kind and ds.attrs["identified"] == 1


def scenario_config(snippet: Path):
    data = load_toml(snippet)
    scenario = registry.get(data.pop("scenario"))
    return scenario.Config.from_dict(data)


@pytest.mark.parametrize("kind, args, check", [
    ("motor", ["synthetic_motor_run_up_low.csv"], lambda c: abs(c.plant.motor_inertia_kgm2 - 13.93) < 0.1),
    ("delay", ["synthetic_delay_low.csv"], lambda c: abs(c.actuator.delay_s - 0.4) < 0.01),
    ("free-decay", ["synthetic_free_decay_low.csv", "--inertia", "1.13"],
     lambda c: abs(c.plant.string_stiffness_nm_per_rad - 10.0) < 0.01 and c.plant.bha_inertia_kgm2 == 1.13),
    ("motor-torque", ["table_4_1_motor_torque.csv", "--tob-sigma", "0.003", "--speed-sigma", "0.003", "--use", "2"],
     lambda c: abs(c.motor_torque_nm - 47.64) < 0.01),
    ("torque-law", ["table_3_3_curves.csv", "--law-speed-unit", "rpm", "--use", "3"],
     lambda c: c.plant.wob_n == 1880.0 and abs(c.plant.law.lambda_d_per_speed_unit - 0.1219) < 1e-4),
])
def test_the_snippet_is_a_config_rigdyn_run_takes(tmp_path, kind, args, check):
    args = [str(RECORDS / a) if a.endswith(".csv") else a for a in args]
    out = tmp_path / "out"
    result = fit(kind, *args, "--out", str(out))
    assert result.exit_code == 0, result.output
    assert f"run it: rigdyn run {out / kind}.toml" in result.stdout
    assert check(scenario_config(out / f"{kind}.toml"))


# --- the thesis tables -----------------------------------------------------------------------------

def test_table_3_1_reproduces_the_existing_fits_and_marks_the_level_it_does_not_identify(tmp_path):
    out = tmp_path / "out"
    result = fit("torque-law", str(RECORDS / "table_3_1_torque_law.csv"), "--law-speed-unit", "rpm", "--out", str(out))
    assert result.exit_code == 1  # ran, but not every estimate is a result
    assert "rigdyn: warning: level 3.79 kN: lambda_s[3.79 kN]" in result.stderr and "NOT IDENTIFIED" in result.stderr
    t = load_table(TABLE_3_1)
    existing = fit_torque_law_by_wob(t["bit_speed_rpm"] * RPM, t["tob_nm"], 1000 * t["wob_kn"], law_speed_unit="rpm")
    found = estimates(out, "torque-law")
    for f in existing:
        label = f"{f.law.wob / 1000:.2f} kN"
        for name in ("lambda_s", "lambda_k", "lambda_d", "lambda_str"):
            assert found[f"{name}[{label}]"]["value"] == pytest.approx(getattr(f.law, name), rel=1e-9)
            assert found[f"{name}[{label}]"]["stderr"] == pytest.approx(f.fit.error(name), rel=1e-9)
    data = json.loads((out / "torque-law.json").read_text())
    assert not data["identified"] and len(data["warnings"]) == 2
    snippet = (out / "torque-law.toml").read_text().splitlines()
    assert all(line.startswith("#") for line in snippet if line.strip())  # nothing runnable
    with pytest.raises(Exception):
        scenario_config(out / "torque-law.toml")
    only = tmp_path / "only"
    result = fit("torque-law", str(RECORDS / "table_3_1_torque_law.csv"), "--law-speed-unit", "rpm", "--levels", "4.89",
                 "--out", str(only))
    assert result.exit_code == 0 and scenario_config(only / "torque-law.toml").plant.law.lambda_k_m == pytest.approx(
        existing[1].law.lambda_k, rel=1e-9)


def test_table_3_2_levels_match_the_fits_of_fig_3_18(tmp_path):
    from rigdyn.scenarios.drill_torque_law import TorqueLawConfig, _raw_fits

    raw = _raw_fits(TorqueLawConfig())
    out = tmp_path / "out"
    result = fit("torque-law", str(RECORDS / "table_3_2_torque_law.csv"), "--law-speed-unit", "rpm",
                 "--levels", "4.12,5.33", "--out", str(out))
    assert result.exit_code == 1  # the 5.33 kN level's lambda_str sits on its bound 0: reported, not a result
    assert "lambda_str[5.33 kN] = " in result.stderr and "sits on a bound" in result.stderr
    found = estimates(out, "torque-law")
    for label, values, ok in zip(raw["labels"], raw["values"], raw["identified"]):
        if not label.startswith("table3.2") or "2.82" in label:
            continue
        level = label.split(" ", 1)[1]
        got = [found[f"{n}[{level}]"]["value"] for n in ("lambda_s", "lambda_k", "lambda_d", "lambda_str")]
        assert np.allclose(got, values, rtol=1e-9, atol=1e-30)
    constant = tmp_path / "constant"
    result = fit("torque-law", str(RECORDS / "table_3_2_torque_law.csv"), "--law-speed-unit", "rpm", "--levels", "2.82",
                 "--constant-friction", "--out", str(constant))
    assert result.exit_code == 0, result.output
    t = load_table(TABLE_3_2)
    rows = np.abs(t["wob_kn"] - 2.82) < 0.3
    lam = estimates(constant, "torque-law")["lambda_k[2.82 kN]"]["value"]
    assert lam == pytest.approx(np.sum(1.5 * t["tob_nm"][rows] * 1000 * t["wob_kn"][rows])
                                / np.sum((1000 * t["wob_kn"][rows]) ** 2), rel=1e-9)  # least squares of T = 2/3 lam W


def test_table_3_3_format_data_give_the_thesis_curves(tmp_path):
    out = tmp_path / "out"
    result = fit("torque-law", str(RECORDS / "table_3_3_curves.csv"), "--law-speed-unit", "rpm", "--out", str(out))
    assert result.exit_code == 0, result.output
    found = estimates(out, "torque-law")
    speed = np.linspace(0.0, 60 * RPM, 121)
    for law in (law for law in table_3_3_laws("rpm") if law.lambda_d > 0):
        label = f"{law.wob / 1000:.2f} kN"
        fitted = TorqueLaw(law.wob, *(found[f"{n}[{label}]"]["value"]
                                      for n in ("lambda_s", "lambda_k", "lambda_d", "lambda_str")), "rpm")
        # the file holds the curves rounded to 1e-4 N m: the fitted curve is the thesis curve to that
        assert np.max(np.abs(slip_torque(speed, fitted) - slip_torque(speed, law))) < 2e-4
        assert found[f"lambda_d[{label}]"]["value"] == pytest.approx(law.lambda_d, abs=5e-4)  # 4 printed digits


def test_table_4_1_gives_eq_4_10_and_says_a_pair_has_no_standard_error(tmp_path):
    out = tmp_path / "out"
    result = fit("motor-torque", str(RECORDS / "table_4_1_motor_torque.csv"), "--out", str(out))
    assert result.exit_code == 1 and "no standard error: two rows determine Eq. 4.10 exactly" in result.stderr
    found = estimates(out, "motor-torque")
    torques = [v["value"] for k, v in found.items() if k.startswith("motor_torque_nm")]
    assert np.allclose(torques, [45.16, 47.64, 45.17, 38.58], atol=0.005)  # the rounded table (spec)
    given = tmp_path / "given"
    result = fit("motor-torque", str(RECORDS / "table_4_1_motor_torque.csv"), "--tob-sigma", "0.003",
                 "--speed-sigma", "0.003", "--out", str(given))
    assert result.exit_code == 0, result.output
    errors = [v["stderr"] for k, v in estimates(given, "motor-torque").items() if k.startswith("motor_torque_nm")]
    assert all(0.05 < e < 1.0 for e in errors)  # the thesis' values lie within the printed rounding of these


def test_a_netcdf_record_fits_as_its_csv_does(tmp_path):
    from rigdyn.identify.records import read_record

    ds = read_record(RECORDS / "synthetic_motor_run_up_low.csv")
    for name in ds.variables:
        ds[name].attrs = {"units": ds[name].attrs["units"]}
    ds.attrs = {}
    ds.to_netcdf(tmp_path / "run_up.nc", engine="h5netcdf")
    a, b = tmp_path / "a", tmp_path / "b"
    assert fit("motor", str(tmp_path / "run_up.nc"), "--out", str(a)).exit_code == 0
    assert fit("motor", str(RECORDS / "synthetic_motor_run_up_low.csv"), "--out", str(b)).exit_code == 0
    ea, eb = estimates(a, "motor"), estimates(b, "motor")
    assert ea["motor_inertia_kgm2"]["value"] == pytest.approx(eb["motor_inertia_kgm2"]["value"], rel=1e-12)


def test_the_fit_command_module_imports_nothing_heavy():
    code = ("import sys, rigdyn.cli_fit; heavy = [m for m in ('numpy', 'xarray', 'matplotlib', 'scipy') "
            "if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
