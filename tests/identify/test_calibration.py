"""Calibration of the standard errors: nominal 95 % intervals hold the truth 90-99 % of the time.

For each kind, 100 (200 where a fit takes milliseconds) seeded synthetic records (the generators of ``examples/records/make_records.py``: the
models with known truth and Gaussian noise) are fitted through the Python functions, and the
intervals estimate +- 1.96 standard errors are counted over every fitted parameter of the kind. With
100 records of p parameters the pooled rate has a binomial standard deviation of about 2 % / sqrt(p)
(less the correlation between the parameters of one record), so 90-99 % is the nominal 95 % within
about 2.5 of those either way.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from rigdyn.identify.records import read_record

ROOT = Path(__file__).resolve().parents[2]
REPETITIONS = 100
CHEAP = 200  # repetitions of the kinds whose fit takes milliseconds
Z95 = 1.959964


def make_records():
    spec = importlib.util.spec_from_file_location("make_records", ROOT / "examples" / "records" / "make_records.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def record(tmp_path: Path, module, columns: dict, i: int):
    path = tmp_path / f"r{i}.csv"
    module.write_csv(path, columns, ["calibration"])
    return read_record(path)


def coverage(hits: dict[str, list[bool]]) -> tuple[float, dict[str, float]]:
    per = {k: float(np.mean(v)) for k, v in hits.items()}
    pooled = float(np.mean([h for v in hits.values() for h in v]))
    print(f"pooled {pooled:.3f}", {k: round(v, 3) for k, v in per.items()})
    return pooled, per


def count(hits, ident, truth: dict[str, float], keys: dict[str, str] | None = None) -> None:
    """Tally whether each estimate's 95 % interval holds its truth, under ``keys[name]`` (default the name)."""
    for name, value in truth.items():
        i = ident.names.index(name)
        key = (keys or {}).get(name, name)
        hits.setdefault(key, []).append(abs(ident.values[i] - value) <= Z95 * ident.stderr[i])


@pytest.mark.slow
def test_torque_law_intervals(tmp_path):
    from rigdyn.drillstring.torque import identify_torque_law

    module, hits = make_records(), {}
    for i in range(REPETITIONS):
        columns, _ = module.torque_law_rows(1000 + i, 0.03)
        ident = identify_torque_law(record(tmp_path, module, columns, i), law_speed_unit="rpm")
        truth, keys = {}, {}
        for level in ident.settings["levels"]:  # the level's label follows its mean WOB: match the truth by WOB
            law = min(module.TORQUE_TRUTH, key=lambda lw: abs(lw.wob - level["wob_n"]))
            for n in ("lambda_s", "lambda_k", "lambda_d", "lambda_str"):
                truth[f"{n}[{level['label']}]"] = getattr(law, n)
                keys[f"{n}[{level['label']}]"] = f"{n}[{law.wob / 1000:.2f} kN]"
        count(hits, ident, truth, keys)
    pooled, _ = coverage(hits)
    assert 0.90 <= pooled <= 0.99


@pytest.mark.slow
def test_motor_run_up_intervals(tmp_path):
    from rigdyn.drillstring.motor import identify_motor

    module, hits = make_records(), {}
    for i in range(CHEAP):
        columns, truth = module.motor_run_up(2000 + i, 0.02)
        ident = identify_motor(record(tmp_path, module, columns, i))
        count(hits, ident, {k: truth[k] for k in ("motor_inertia_kgm2", "motor_damping_nms_per_rad")})
    pooled, _ = coverage(hits)
    assert 0.90 <= pooled <= 0.99


@pytest.mark.slow
def test_motor_torque_intervals(tmp_path):
    from rigdyn.drillstring.motor import identify_motor_torque

    module, hits = make_records(), {}
    truth = {-0.06: (45.3, 10.4), -0.056: (47.5, 11.7), -0.0535: (45.3, 11.5), -0.036: (38.3, 12.7)}
    speeds = np.array([2.29, 2.86, 3.44])
    for i in range(CHEAP):
        rng = np.random.default_rng(3000 + i)
        rows = {"command [%]": [], "speed [rad/s]": [], "tob [N m]": []}
        expected = {}
        for command, (torque, damping) in truth.items():
            rows["command [%]"] += [100 * command] * speeds.size
            rows["speed [rad/s]"] += list(speeds)
            rows["tob [N m]"] += list(torque - damping * speeds + rng.normal(0.0, 0.05, speeds.size))
            label = f"T_c = {100 * command:.2f} %"
            expected[f"motor_torque_nm[{label}]"] = torque
            expected[f"motor_damping_nms_per_rad[{label}]"] = damping
        count(hits, identify_motor_torque(record(tmp_path, module, rows, i), tob_sigma=0.05), expected)
    pooled, _ = coverage(hits)
    assert 0.90 <= pooled <= 0.99


@pytest.mark.slow
def test_free_decay_intervals(tmp_path):
    from rigdyn.identify.free_decay import identify_free_decay_record

    module, hits = make_records(), {}
    names = ("natural_frequency_rad_s", "damping_ratio", "string_stiffness_nm_per_rad", "string_damping_nms_per_rad")
    for i in range(CHEAP):
        columns, truth = module.free_decay(4000 + i, 0.3, duration=10.0)
        ident = identify_free_decay_record(record(tmp_path, module, columns, i), inertia=1.13)
        count(hits, ident, {k: truth[k] for k in names})
    pooled, _ = coverage(hits)
    assert 0.90 <= pooled <= 0.99


@pytest.mark.slow
def test_delay_intervals(tmp_path):
    from rigdyn.identify.dead_time import identify_delay

    module, hits = make_records(), {}
    for i in range(REPETITIONS):
        columns, truth = module.delay(5000 + i, 0.2, duration=12.0)
        ident = identify_delay(record(tmp_path, module, columns, i), max_dead_time=1.0)
        count(hits, ident, {"dead_time_s": truth["dead_time_s"], "time_constant_s": truth["time_constant_s"],
                            "gain": truth["gain"], "offset": truth["offset_percent"] / 100})
    pooled, _ = coverage(hits)
    assert 0.90 <= pooled <= 0.99
