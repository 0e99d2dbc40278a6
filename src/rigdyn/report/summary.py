"""summary.json: every thesis number next to the reproduced one, its tolerance and whether it holds.

Layout::

    {"rigdyn_version": "0.1.0", "quick": false,
     "counts": {"predicted": {"held": 40, "not held": 3, "not judged": 0}, ...},
     "scenarios": {"fig4.3": {"title": "...", "seconds": 1.2, "status": "ok",
        "quantities": {"bit_speed_peak_frequency_hz":
            {"basis": "calibrated", "thesis": 0.545, "reproduced": 0.546, "unit": "Hz",
             "tolerance": 0.005, "tolerance_reason": "printed to 3 decimals", "ok": true,
             "explanation": "J was chosen to hit it"}}}}}

``basis`` says what kind of evidence a quantity is (:class:`~rigdyn.scenarios.base.Quantity`). A claim
has a ``"claim"`` string; a failed scenario has ``"status": "failed"``, an ``"error"`` line and empty
``"quantities"``. Non-finite numbers are written as ``null`` (strict JSON).
"""

from __future__ import annotations

import datetime
import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import rigdyn
from rigdyn.scenarios.base import BASES, Quantity, git_sha

UNEXPLAINED = "unexplained"  # the explanation of a quantity that does not hold and says nothing

__all__ = ["UNEXPLAINED", "build_summary", "quantity_entry", "scenario_entry", "verdict_counts", "write_summary"]


def quantity_entry(quantity: Quantity) -> dict[str, Any]:
    """Return the summary.json entry of one quantity.

    Parameters
    ----------
    quantity : Quantity
        The compared number or claim.

    Returns
    -------
    dict[str, Any]
        ``basis``, ``thesis``, ``reproduced``, ``unit``, ``tolerance``, ``tolerance_reason``, ``ok``,
        ``explanation`` (``"unexplained"`` for a quantity that does not hold and gives no reason) and,
        where there is one, ``claim``.
    """
    explanation = quantity.explanation
    if quantity.ok is False and not explanation:
        explanation = UNEXPLAINED
    entry = {
        "basis": quantity.basis,
        "thesis": _finite(quantity.thesis),
        "reproduced": _finite(quantity.reproduced),
        "unit": quantity.unit,
        "tolerance": _finite(quantity.tolerance),
        "tolerance_reason": quantity.tolerance_reason,
        "ok": quantity.ok,
        "explanation": explanation,
    }
    if quantity.claim is not None:
        entry["claim"] = quantity.claim
    return entry


def verdict_counts(scenarios: Mapping[str, Mapping[str, Any]]) -> dict[str, dict[str, int]]:
    """Count the quantities of every basis by outcome.

    Parameters
    ----------
    scenarios : Mapping[str, Mapping[str, Any]]
        summary.json's ``scenarios``.

    Returns
    -------
    dict[str, dict[str, int]]
        Basis to ``{"held": n, "not held": n, "not judged": n}``, every basis in the order of
        :data:`~rigdyn.scenarios.base.BASES`.
    """
    counts = {basis: {"held": 0, "not held": 0, "not judged": 0} for basis in BASES}
    for entry in scenarios.values():
        for q in entry["quantities"].values():
            counts[q["basis"]][{True: "held", False: "not held", None: "not judged"}[q["ok"]]] += 1
    return counts


def scenario_entry(
    title: str,
    seconds: float,
    quantities: Mapping[str, Quantity] | None = None,
    error: str | None = None,
) -> dict[str, Any]:
    """Return the summary.json entry of one scenario.

    Parameters
    ----------
    title : str
        The scenario's title.
    seconds : float
        Wall time the scenario took (run, metrics, plot and writing its files).
    quantities : Mapping[str, Quantity] or None, optional
        Its metrics, for a scenario that finished.
    error : str or None, optional
        One line saying why it failed; its presence makes the status ``"failed"``.

    Returns
    -------
    dict[str, Any]
        ``title``, ``seconds``, ``status``, ``quantities`` and, when failed, ``error``.
    """
    entry: dict[str, Any] = {
        "title": title,
        "seconds": round(float(seconds), 3),
        "status": "ok" if error is None else "failed",
        "quantities": {name: quantity_entry(q) for name, q in (quantities or {}).items()},
    }
    if error is not None:
        entry["error"] = " ".join(error.split())  # one line whatever the exception's message holds
    return entry


def build_summary(scenarios: Mapping[str, Mapping[str, Any]], *, quick: bool) -> dict[str, Any]:
    """Assemble the whole summary.

    Parameters
    ----------
    scenarios : Mapping[str, Mapping[str, Any]]
        Scenario id to its :func:`scenario_entry`, in the order to report them.
    quick : bool
        Whether the reduced CI sizes were run.

    Returns
    -------
    dict[str, Any]
        The summary.json document: version, time of writing (UTC), mode, :func:`verdict_counts`,
        the scenarios and, in a git checkout, the commit.
    """
    summary = {
        "rigdyn_version": rigdyn.__version__,
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "quick": bool(quick),
        "counts": verdict_counts(scenarios),
        "scenarios": dict(scenarios),
    }
    sha = git_sha()
    if sha is not None:
        summary["git_sha"] = sha
    return summary


def write_summary(summary: Mapping[str, Any], path: str | Path) -> Path:
    """Write summary.json atomically, so an interrupt never leaves a truncated file.

    Parameters
    ----------
    summary : Mapping[str, Any]
        The document from :func:`build_summary`.
    path : str or Path
        Where to write it.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    partial = path.with_name(path.name + ".partial")
    partial.write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    os.replace(partial, path)
    return path


def _finite(value: float | None) -> float | None:
    return value if value is not None and math.isfinite(value) else None
