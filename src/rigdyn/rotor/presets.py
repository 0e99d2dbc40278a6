"""Parameter sets of the rotor rig named after their source, read from the thesis tables in rigdyn/data."""

from __future__ import annotations

import csv
import io
from importlib import resources

from rigdyn.rotor.model import RotorParams

TABLE_5_2 = "table_5_2_rotor_parameters.csv"
TABLE_5_3 = "table_5_3_rotor_response_windows.csv"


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
