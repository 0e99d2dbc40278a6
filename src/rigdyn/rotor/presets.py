"""Parameter sets of the rotor rig named after their source, read from the thesis tables in rigdyn/data."""

from __future__ import annotations

import csv
import io
from importlib import resources

from rigdyn.rotor.model import RotorParams

TABLE_5_2 = "table_5_2_rotor_parameters.csv"
TABLE_5_3 = "table_5_3_rotor_response_windows.csv"
TABLE_5_1 = "table_5_1_rotor_experiments.csv"


def read_table(name: str) -> list[dict[str, str]]:
    """Rows of a packaged thesis table, skipping its ``#`` provenance lines."""
    text = resources.files("rigdyn").joinpath("data", name).read_text(encoding="utf-8")
    lines = [line for line in text.splitlines() if line.strip() and not line.startswith("#")]
    return list(csv.DictReader(io.StringIO("\n".join(lines))))


def table_5_2(**changes: float) -> RotorParams:
    """Thesis Table 5.2 (estimated rig parameters, SI), with ``omega``, ``phi0`` etc. as given.

    The unbalance of the model is m rho = 0.038 kg * 0.025 m = 9.5e-4 kg m.
    """
    values = {row["symbol"]: float(row["value"]) for row in read_table(TABLE_5_2)}
    return RotorParams(**values).replace(**changes)


def table_5_3_windows() -> dict[str, dict[str, float]]:
    """Thesis Table 5.3: response -> {numerical_from, numerical_to, experimental_from, ...} [rad/s]."""
    return {row["response"]: {k: float(v) for k, v in row.items() if k != "response"}
            for row in read_table(TABLE_5_3)}


def table_5_1_experiments() -> dict[str, dict[str, float | str]]:
    """Thesis Table 5.1: figure -> {sweep, point, added_mass_kg [kg], radius_m [m], imbalance_kgm [kg m]}.

    The imbalance of each condition is its added mass at ``radius_m`` (0.025 m, the printed products:
    20.7 g * 0.025 m = 517.5e-6 kg m); ``point`` (A or B) is where the rig measured the rotor's motion.
    """
    out: dict[str, dict[str, float | str]] = {}
    for row in read_table(TABLE_5_1):
        # the printed values to 9 digits (g -> kg and the quotient are not exact in binary)
        mass, imbalance = float(f"{float(row['added_mass_g']) / 1000.0:.9g}"), float(row["imbalance_kgm"])
        out[row["figure"]] = {"sweep": row["sweep"], "point": row["point"], "added_mass_kg": mass,
                              "radius_m": float(f"{imbalance / mass:.9g}"), "imbalance_kgm": imbalance}
    return out
