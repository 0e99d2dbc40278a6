"""Thesis parameter sets and tables of the drill-string rig (chapters 3-4), named after their source.

The tables are CSV files in ``rigdyn/data`` whose leading ``#`` lines state their provenance. The
BHA inertias are not given in the thesis: they are inferred from the reported frequencies
(``docs/readings.md``) and marked as such; a user sets their own.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from importlib import resources
from typing import Literal

import numpy as np

from rigdyn.drillstring.control import SlidingModeParams, window_fields
from rigdyn.drillstring.models import OneDofParams, TwoDofParams
from rigdyn.drillstring.torque import SpeedUnit, TorqueLaw
from rigdyn.errors import ConfigError

PDC_3_875_RADIUS = 3.875 * 0.0254 / 2  # radius of the 3 7/8" PDC bit [m], Table 3.3
INFERRED_J_16_DISKS = 1.62  # BHA inertia with 16 disks [kg m^2], inferred from Fig. 4.3 (spec)
INFERRED_J_12_DISKS = 1.13  # BHA inertia with 12 disks [kg m^2], inferred from Fig. 4.8 (spec)
WOB_12_DISKS = 1760.0  # weight on bit of 12 disks [N], section 4.3.2
ACTUATOR_DELAY = 0.4  # motor delay [s], section 4.6
ACTUATOR_FLOOR = 22.62  # motor torque at T_c = 0 % [N m], section 4.6 / Eq. 4.11
OPEN_LOOP_TORQUE = 39.57  # motor torque of the Fig. 4.8 run [N m], section 4.3.2
FIG_4_21_WINDOWS = ((60.6, 110.46), (150.4, 210.2))  # controller on [s], section 4.6

ZeroRows = Literal["kinetic", "literal"]


@dataclass(frozen=True)
class Table:
    """A thesis table: its columns by name, the printed text of each cell and the provenance lines."""

    columns: dict[str, np.ndarray | list[str]]
    provenance: tuple[str, ...]
    text: dict[str, list[str]]

    def __getitem__(self, name: str):
        if name not in self.columns:
            raise ConfigError("column", name, ", ".join(self.columns))
        return self.columns[name]

    def __len__(self) -> int:
        return len(next(iter(self.columns.values())))


def load_table(name: str) -> Table:
    """Read ``rigdyn/data/<name>.csv`` (numeric columns as float arrays, others as lists of str).

    Parameters
    ----------
    name : str
        File stem, e.g. ``"table_3_3_torque_law_pdc_3_875in_sandstone"``.
    """
    path = resources.files("rigdyn.data").joinpath(f"{name}.csv")
    if not path.is_file():
        raise ConfigError("table", name, "the stem of a CSV file in rigdyn/data")
    text = path.read_text()
    lines = text.splitlines()
    header = tuple(line[1:].strip() for line in lines if line.startswith("#"))
    rows = list(csv.DictReader(io.StringIO("\n".join(line for line in lines if not line.startswith("#")))))
    columns: dict = {}
    text: dict = {}
    for key in rows[0]:
        text[key] = [r[key].strip() for r in rows]
        try:
            columns[key] = np.array([float(v) for v in text[key]])
        except ValueError:
            columns[key] = text[key]
    return Table(columns, header, text)


TABLE_3_1 = "table_3_1_pdc_2_75in_sandstone"
TABLE_3_2 = "table_3_2_rollercone_3_875in"
TABLE_3_3 = "table_3_3_torque_law_pdc_3_875in_sandstone"
TABLE_4_1 = "table_4_1_motor_torque_pairs"
TABLE_4_2 = "table_4_2_motor_inertia_damping"
TABLE_4_3 = "table_4_3_smc_experiments"


def table_3_3_laws(speed_unit: SpeedUnit, zero_rows: ZeroRows = "kinetic") -> list[TorqueLaw]:
    """The torque laws of Table 3.3, one per WOB row, in the given speed reading.

    Parameters
    ----------
    speed_unit : {'rpm', 'rad/s'}
        Which speed the printed lambda_d, lambda_str refer to: 'rpm' reproduces Fig. 3.18,
        'rad/s' is how chapter 4 uses them (spec).
    zero_rows : {'kinetic', 'literal'}
        The 0.94 and 0.85 kN rows print lambda_s = lambda_d = 0, which read literally gives zero
        torque. 'kinetic' (default, spec) reads them as constant kinetic friction
        (lambda_s := lambda_k, no decay); 'literal' keeps the printed zeros.
    """
    if zero_rows not in ("kinetic", "literal"):
        raise ConfigError("zero_rows", zero_rows, "'kinetic' or 'literal'")
    t = load_table(TABLE_3_3)
    laws = []
    for wob, ls, lk, ld, lstr in zip(t["wob_kn"], t["lambda_s"], t["lambda_k"], t["lambda_d"], t["lambda_str"]):
        if zero_rows == "kinetic" and ls == 0.0 and ld == 0.0:
            ls = lk
        laws.append(TorqueLaw(1000.0 * float(wob), float(ls), float(lk), float(ld), float(lstr), speed_unit))
    return laws


def table_3_3_law(wob_kn: float, speed_unit: SpeedUnit = "rad/s") -> TorqueLaw:
    """The Table 3.3 row with this WOB [kN] (exactly as printed, e.g. 2.19), in the given reading."""
    for law in table_3_3_laws(speed_unit):
        if math.isclose(law.wob, 1000.0 * wob_kn, abs_tol=1e-6):
            return law
    rows = ", ".join(f"{w:g}" for w in load_table(TABLE_3_3)["wob_kn"])
    raise ConfigError("wob_kn", wob_kn, f"one of the Table 3.3 rows {rows} [kN]")


def fig_4_3_params(bha_inertia: float = INFERRED_J_16_DISKS) -> OneDofParams:
    """1-DOF setup of Fig. 4.3: Table 3.3 row 2.19 kN (rad/s reading), J inferred (16 disks)."""
    return OneDofParams(**table_3_3_law(2.19, "rad/s").fields(), bha_inertia=bha_inertia)


def fig_4_8_params(bha_inertia: float = INFERRED_J_12_DISKS) -> TwoDofParams:
    """2-DOF setup of Fig. 4.8 and the control results: W_b = 1.76 kN (12 disks) with the friction of
    the Table 3.3 row 1.88 kN (the nearest measured row), rad/s reading, J inferred (12 disks)."""
    law = table_3_3_law(1.88, "rad/s").with_wob(WOB_12_DISKS)
    return TwoDofParams(**law.fields(), bha_inertia=bha_inertia)


def smc_case(case: Literal[1, 2], switch_on: float = 30.0, **changes) -> SlidingModeParams:
    """The sliding-mode settings of section 4.4.2: case 1 (w_d = 3.1 rad/s, lambda = 0.8) or case 2
    (w_d = 5 rad/s, lambda = 1), switched on at ``switch_on`` [s] and left on."""
    if case not in (1, 2):
        raise ConfigError("case", case, "1 or 2")
    speed, gain = (3.1, 0.8) if case == 1 else (5.0, 1.0)
    return SlidingModeParams(**window_fields([(switch_on, math.inf)]), target_speed=speed, surface_gain=gain,
                             open_loop_torque=OPEN_LOOP_TORQUE, **changes)


def table_4_3_settings() -> dict[str, dict[str, float]]:
    """The six controller settings of Table 4.3 (cases a-f) as SlidingModeParams fields, with the
    thesis' measured vibration reduction [%] under ``"vibration_reduction_percent"``."""
    t = load_table(TABLE_4_3)
    out = {}
    for i, case in enumerate(t["case"]):
        out[case] = {"target_speed": t["omega_d_rad_s"][i], "surface_gain": t["lambda"][i],
                     "ct_hat": t["ct_hat_nms_per_rad"][i], "m_ct": t["m_ct"][i], "jt_hat": t["jt_hat_kgm2"][i],
                     "m_jt": t["m_jt"][i], "vibration_reduction_percent": t["vibration_reduction_percent"][i]}
    return out
