"""Make the example records of ``rigdyn fit`` in ``src/rigdyn/data/records/`` (format: ``docs/fit.md``).

Thesis tables, rewritten in the documented format (values as printed):

* ``table_3_1_torque_law.csv``, ``table_3_2_torque_law.csv``: the raw TOB, WOB, bit speed rows of
  Tables 3.1 and 3.2 (``rigdyn fit torque-law``);
* ``table_3_3_curves.csv``: the Table 3.3 curves (rpm reading, the seven rows with a decay) evaluated
  at 15 bit speeds from 1 to 60 rpm per row: the data Table 3.3 was fitted to are not printed, so these
  are its curves, noise-free, rounded to 0.1 mN m (``rigdyn fit torque-law --law-speed-unit rpm``
  returns Table 3.3);
* ``table_4_1_motor_torque.csv``: Table 4.1 (``rigdyn fit motor-torque``).

Synthetic records, made by rigdyn's models (or scipy's integrator where the fit's own closed form
would make the test circular) with known truth and Gaussian measurement noise from
``numpy.random.default_rng(seed)``; the truth, the noise and the seed are in each file's ``#`` lines.
Each at two noise levels (``..._low.csv``, ``..._high.csv``):

* ``synthetic_torque_law_*``: Eq. 3.1 at two WOB levels (2.1 kN with lambda_k = 0.0048 m, and 1.6 kN),
  WOB jittered by 15 N per row, 30 bit speeds 0.5-60 rpm each, TOB noise 0.03 / 0.1 N m;
* ``synthetic_motor_run_up_*``: J_t w' + c_t w = T_t from rest (J_t = 13.93 kg m^2, c_t = 11.38 N m s/rad)
  under the requested torque T_c = -1.327 % (T_t = 28.414 N m by Eq. 4.11), 12 s at 100 Hz, speed noise
  0.01 / 0.04 rad/s;
* ``synthetic_free_decay_*``: J theta'' + c theta' + k theta = 0 of the BHA on the shaft (J = 1.13 kg m^2,
  k = 10 N m/rad, c = 0.3 N m s/rad), released from 20 deg, integrated by scipy's DOP853, 20 s at 100 Hz,
  angle noise 0.05 / 0.3 deg;
* ``synthetic_delay_*``: a command T_c [%] (a slow square wave and a sine, 0-12 % as Fig. 4.16) and the
  response T_hat [%] of tau y' + y = K u(t - L) + b (L = 0.4 s, tau = 0.1 s, K = 0.8008, b = 0.4077 %:
  the two maps of Eq. 4.11), the model's exact response to the command taken linear over 1 ms steps,
  30 s at 100 Hz, response noise 0.05 / 0.2 %.

    python examples/records/make_records.py [--out DIR]

The functions ``torque_law_rows``, ``motor_run_up``, ``free_decay``, ``delay`` return one record as
(columns {header: values}, truth {name: value}) for any seed and noise; the tests use them.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from rigdyn.drillstring.motor import first_order_response, motor_torque_at_request, requested_torque_percent
from rigdyn.drillstring.presets import TABLE_3_1, TABLE_3_2, TABLE_4_1, load_table, table_3_3_laws
from rigdyn.drillstring.torque import TorqueLaw, slip_torque

OUT = Path(__file__).resolve().parents[2] / "src" / "rigdyn" / "data" / "records"
RPM = math.pi / 30.0
SEED = 20260417
MADE_BY = "made by examples/records/make_records.py"

TORQUE_TRUTH = (TorqueLaw(2100.0, 0.0062, 0.0048, 0.3, 1.5e-5, "rpm"),
                TorqueLaw(1600.0, 0.0060, 0.0045, 0.15, 2.0e-5, "rpm"))
TORQUE_NOISE_NM = {"low": 0.03, "high": 0.1}
MOTOR_TRUTH = {"motor_inertia_kgm2": 13.93, "motor_damping_nms_per_rad": 11.38}
MOTOR_COMMAND_PERCENT = -1.327  # T_c giving T_t = 28.41 N m through Eq. 4.11
MOTOR_NOISE_RAD_S = {"low": 0.01, "high": 0.04}
DECAY_TRUTH = {"inertia_kgm2": 1.13, "string_stiffness_nm_per_rad": 10.0, "string_damping_nms_per_rad": 0.3}
DECAY_NOISE_DEG = {"low": 0.05, "high": 0.3}
DELAY_TRUTH = {"dead_time_s": 0.4, "time_constant_s": 0.1, "gain": 0.8008, "offset_percent": 0.4077}
DELAY_NOISE_PERCENT = {"low": 0.05, "high": 0.2}


def torque_law_rows(seed: int, noise_nm: float, laws=TORQUE_TRUTH, speeds_rpm=None):
    """Rows of (bit speed [rpm], TOB [N m], WOB [kN]) from Eq. 3.1 at each law's WOB, WOB jittered by 15 N."""
    rng = np.random.default_rng(seed)
    speeds = np.linspace(0.5, 60.0, 30) if speeds_rpm is None else np.asarray(speeds_rpm, dtype=float)
    speed, tob, wob = [], [], []
    for law in laws:
        w = law.wob + rng.normal(0.0, 15.0, speeds.size)
        t = np.array([float(slip_torque(s * RPM, law.with_wob(W))) for s, W in zip(speeds, w)])
        speed += list(speeds)
        tob += list(t + rng.normal(0.0, noise_nm, speeds.size))
        wob += list(w / 1000.0)
    truth = {f"{name}[{law.wob / 1000:.2f} kN]": getattr(law, name) for law in laws
             for name in ("lambda_s", "lambda_k", "lambda_d", "lambda_str")}
    return {"bit_speed [rpm]": speed, "tob [N m]": tob, "wob [kN]": wob}, truth


def motor_run_up(seed: int, noise_rad_s: float, duration: float = 12.0, step: float = 0.01):
    """A run-up from rest under a constant requested torque: time [s], motor speed [rad/s], command [%]."""
    t = np.arange(round(duration / step) + 1) * step
    torque = float(motor_torque_at_request(MOTOR_COMMAND_PERCENT))
    w = first_order_response(t, torque, MOTOR_TRUTH["motor_inertia_kgm2"], MOTOR_TRUTH["motor_damping_nms_per_rad"])
    w = w + np.random.default_rng(seed).normal(0.0, noise_rad_s, t.size)
    return ({"time [s]": t, "motor_speed [rad/s]": w, "command [%]": np.full(t.size, MOTOR_COMMAND_PERCENT)},
            dict(MOTOR_TRUTH, motor_torque_nm=torque))


def free_decay(seed: int, noise_deg: float, duration: float = 20.0, step: float = 0.01, offset_deg: float = 0.7):
    """A torsional free decay from 20 deg at rest: time [s], angle [deg] (with a sensor offset)."""
    J, k, c = (DECAY_TRUTH[n] for n in ("inertia_kgm2", "string_stiffness_nm_per_rad", "string_damping_nms_per_rad"))
    t = np.arange(round(duration / step) + 1) * step
    sol = solve_ivp(lambda _, y: [y[1], -(c * y[1] + k * y[0]) / J], (0.0, t[-1]), [math.radians(20.0), 0.0],
                    t_eval=t, method="DOP853", rtol=1e-11, atol=1e-13)
    angle = np.degrees(sol.y[0]) + offset_deg + np.random.default_rng(seed).normal(0.0, noise_deg, t.size)
    omega_n = math.sqrt(k / J)
    truth = dict(DECAY_TRUTH, natural_frequency_rad_s=omega_n, damping_ratio=c / (2 * math.sqrt(k * J)))
    return {"time [s]": t, "angle [deg]": angle}, truth


def command_percent(t):
    """The delay record's command T_c [%]: a slow square wave (smoothed over 20 ms) and a sine, 0-12 %."""
    return 6.0 + 3.0 * np.tanh(np.sin(2 * math.pi * 0.11 * t + 0.3) / 0.02) + 2.0 * np.sin(2 * math.pi * 0.37 * t)


def delay(seed: int, noise_percent: float, duration: float = 30.0, step: float = 0.01, substeps: int = 10):
    """Command T_c and response T_hat [%] of the first-order-plus-dead-time actuator.

    The response is the exact solution for the command taken linear over steps of ``step / substeps``
    (:func:`rigdyn.identify.dead_time.fopdt_response`, checked against scipy's DOP853 in
    ``tests/identify/test_dead_time.py``), sampled every ``step``.
    """
    from rigdyn.identify.dead_time import fopdt_response

    L, tau, K, b = (DELAY_TRUTH[n] for n in ("dead_time_s", "time_constant_s", "gain", "offset_percent"))
    h = step / substeps
    lead = round(2.0 / step) * substeps  # start 2 s (20 time constants) early: the start value is forgotten
    fine = (np.arange(round(duration / step) * substeps + lead + 1) - lead) * h
    tc = (np.arange(fine.size + round(L / h) + substeps) - lead - round(L / h) - substeps) * h
    y0 = K * float(command_percent(tc[:1])[0]) + b
    response = fopdt_response(fine, tc, command_percent(tc), L, tau, K, b, y0)[lead::substeps]
    t = fine[lead::substeps]
    response = response + np.random.default_rng(seed).normal(0.0, noise_percent, t.size)
    return {"time [s]": t, "command [%]": command_percent(t), "response [%]": response}, dict(DELAY_TRUTH)


def write_csv(path: Path, columns: dict, comments: list[str], digits: dict[str, int] | None = None) -> None:
    """A record in the documented format: ``#`` comments, a ``name [unit]`` header, rows of numbers."""
    digits = digits or {}
    names = list(columns)
    arrays = [np.asarray(columns[n], dtype=float) for n in names]
    lines = [f"# {c}" for c in comments] + [",".join(names)]
    for row in zip(*arrays):
        lines.append(",".join(f"{v:.{digits.get(n, 6)}f}" if n in digits else f"{v:.8g}" for n, v in zip(names, row)))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _truth_line(truth: dict) -> str:
    return "truth: " + ", ".join(f"{k} = {v:.8g}" for k, v in truth.items())


def main(out: Path = OUT) -> None:
    out.mkdir(parents=True, exist_ok=True)
    # thesis tables, as printed
    for name, stem, title in ((TABLE_3_1, "table_3_1_torque_law", "Table 3.1 of the thesis: 2 3/4in PDC bit on sandstone"),
                              (TABLE_3_2, "table_3_2_torque_law", "Table 3.2 of the thesis: 3 7/8in roller-cone bit")):
        t = load_table(name)
        text = t.text
        lines = [f"# {title}, steady-state averages as printed (rigdyn/data/{name}.csv)", f"# {MADE_BY}",
                 "bit_speed [rpm],tob [N m],wob [kN]"]
        lines += [f"{s},{q},{w}" for s, q, w in zip(text["bit_speed_rpm"], text["tob_nm"], text["wob_kn"])]
        (out / f"{stem}.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    laws = [law for law in table_3_3_laws("rpm") if law.lambda_d > 0]
    speeds = np.linspace(1.0, 60.0, 15)
    rows = {"bit_speed [rpm]": [], "tob [N m]": [], "wob [kN]": [], "level [1]": []}
    for i, law in enumerate(laws):
        rows["level [1]"] += [i + 1] * speeds.size
        rows["bit_speed [rpm]"] += list(speeds)
        rows["tob [N m]"] += list(slip_torque(speeds * RPM, law))
        rows["wob [kN]"] += [law.wob / 1000.0] * speeds.size
    write_csv(out / "table_3_3_curves.csv", rows,
              ["The Table 3.3 curves of the thesis (Eq. 3.1, rpm reading; the seven rows with a decay), 3 7/8in PDC "
               "bit on sandstone,", "evaluated at 15 bit speeds from 1 to 60 rpm per row: not measurements (the data "
               "Table 3.3 was fitted to are not printed).", "Fitted with --law-speed-unit rpm they return Table 3.3. The column level marks the rows of one row of the "
               "table (their WOB differ by less than the default level gap).",
               MADE_BY], {"bit_speed [rpm]": 4, "tob [N m]": 4, "wob [kN]": 2, "level [1]": 0})
    t = load_table(TABLE_4_1)
    lines = ["# Table 4.1 of the thesis: one-minute drilling averages with the rigid shaft; rows in pairs at one "
             "requested torque", "# (command = T_c, torque_estimate = T_hat, % of the converter's capacity; "
             f"rigdyn/data/{TABLE_4_1}.csv)", f"# {MADE_BY}",
             "no [1],command [%],wob [kN],speed [rad/s],tob [N m],torque_estimate [%]"]
    lines += [",".join(t.text[c][i] for c in ("no", "tc_percent", "wob_kn", "speed_rad_s", "tob_nm", "t_hat_percent"))
              for i in range(len(t))]
    (out / "table_4_1_motor_torque.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    # synthetic records
    for level, seed in (("low", SEED), ("high", SEED + 1)):
        noise = TORQUE_NOISE_NM[level]
        columns, truth = torque_law_rows(seed, noise)
        write_csv(out / f"synthetic_torque_law_{level}.csv", columns,
                  ["SYNTHETIC: Eq. 3.1 (rpm reading) at two WOB levels, WOB jittered by 15 N (sd) per row",
                   _truth_line(truth), f"noise: Gaussian, sd {noise} N m on tob; seed = {seed}", MADE_BY])
        noise = MOTOR_NOISE_RAD_S[level]
        columns, truth = motor_run_up(seed, noise)
        write_csv(out / f"synthetic_motor_run_up_{level}.csv", columns,
                  ["SYNTHETIC: run-up J_t w' + c_t w = T_t from rest, T_t from the command by Eq. 4.11",
                   _truth_line(truth), f"noise: Gaussian, sd {noise} rad/s on motor_speed; seed = {seed}", MADE_BY],
                  {"time [s]": 2, "motor_speed [rad/s]": 5, "command [%]": 3})
        noise = DECAY_NOISE_DEG[level]
        columns, truth = free_decay(seed, noise)
        write_csv(out / f"synthetic_free_decay_{level}.csv", columns,
                  ["SYNTHETIC: torsional free decay J theta'' + c theta' + k theta = 0 from 20 deg, sensor offset "
                   "0.7 deg (scipy DOP853)", _truth_line(truth),
                   f"noise: Gaussian, sd {noise} deg on angle; seed = {seed}", MADE_BY],
                  {"time [s]": 2, "angle [deg]": 5})
        noise = DELAY_NOISE_PERCENT[level]
        columns, truth = delay(seed, noise)
        write_csv(out / f"synthetic_delay_{level}.csv", columns,
                  ["SYNTHETIC: actuator tau y' + y = K u(t - L) + b, command T_c and response T_hat (exact for the command "
                   "linear over 1 ms)",
                   _truth_line(truth), f"noise: Gaussian, sd {noise} % on response; seed = {seed}", MADE_BY],
                  {"time [s]": 2, "command [%]": 5, "response [%]": 5})


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT)
    main(parser.parse_args().out)
