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
import hashlib
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import rigdyn
from rigdyn.config import Config
from rigdyn.scenarios.base import BASES, Quantity, git_sha

UNEXPLAINED = "unexplained"  # the explanation of a quantity that does not hold and says nothing
THESIS_SETUP = "thesis setup"  # an entry run with the scenario's own config (or its quick sizes)
YOUR_CONFIGURATION = "your configuration"  # an entry run with a config that changes some field

__all__ = ["THESIS_SETUP", "UNEXPLAINED", "YOUR_CONFIGURATION", "build_summary", "quantity_entry", "scenario_entry", "verdict_counts", "write_summary"]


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
    if quantity.of_config:
        entry["of_config"] = True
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
    *,
    config: Config | None = None,
    changed: Sequence[str] = (),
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
    config : Config, optional
        The configuration it ran with; its SHA-256 is recorded as ``config_hash``.
    changed : sequence of str
        The fields in which ``config`` differs from the scenario's thesis setup (or its quick sizes,
        for a quick run). With any, the entry is ``"setup": "your configuration"``: the thesis numbers
        belong to another setup, so each quantity is written without them and without a verdict, except
        those whose thesis number is of the setup the config selects (``of_config``).

    Returns
    -------
    dict[str, Any]
        ``title``, ``seconds``, ``status``, ``quantities``, ``created`` (UTC), ``setup``, with a config
        ``config_hash``, in a git checkout ``git_sha``, with changes ``changed``, when failed ``error``.
    """
    entries = {name: quantity_entry(q) for name, q in (quantities or {}).items()}
    if changed:  # a quantity whose thesis number is of the setup this config selects stays compared
        entries = {name: q if q.get("of_config") else _own_setup(q) for name, q in entries.items()}
    entry: dict[str, Any] = {
        "title": title,
        "seconds": round(float(seconds), 3),
        "status": "ok" if error is None else "failed",
        "quantities": entries,
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "setup": YOUR_CONFIGURATION if changed else THESIS_SETUP,
    }
    if changed:
        entry["changed"] = list(changed)
    if config is not None:
        entry["config_hash"] = hashlib.sha256(config.model_dump_json().encode()).hexdigest()
    sha = git_sha()
    if sha is not None:
        entry["git_sha"] = sha
    if error is not None:
        entry["error"] = " ".join(error.split())  # one line whatever the exception's message holds
    return entry


def _own_setup(q: dict[str, Any]) -> dict[str, Any]:
    """A quantity of a user's configuration: its number, without the thesis' and a verdict on it."""
    return {**q, "thesis": None, "tolerance": None, "tolerance_reason": None, "ok": None,
            "explanation": "your configuration: the thesis number belongs to the thesis setup, so it is not "
                           "compared" + (f" (for the thesis setup: {q['explanation']})" if q["explanation"] else "")}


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
