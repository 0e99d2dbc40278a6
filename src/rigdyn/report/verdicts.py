"""The expected verdicts: which quantities hold, so that a flipped verdict is caught.

``rigdyn/data/expected_verdicts.json`` holds, for the quick and the full run of every registered
scenario with its default configuration, the ``ok`` of each quantity (``null`` where it is not
judged)::

    {"quick": {"fig4.3": {"bit_speed_peak_frequency_hz": true, ...}, ...}, "full": {...}}

``rigdyn reproduce --strict`` and the test suite compare a run with it. After a deliberate change of
a verdict it is rewritten from a run's summary.json with ``python3 dev.py verdicts`` (quick) or
``python3 dev.py verdicts --full``, and committed with the change that caused it.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

__all__ = ["EXPECTED_PATH", "differences", "expected_verdicts", "record", "verdicts"]

EXPECTED_PATH = Path(str(resources.files("rigdyn") / "data" / "expected_verdicts.json"))

Verdicts = dict[str, dict[str, bool | None]]


def verdicts(summary: Mapping[str, Any]) -> Verdicts:
    """Return scenario id -> quantity -> ``ok`` of a summary.json document.

    Parameters
    ----------
    summary : Mapping[str, Any]
        The document of :func:`rigdyn.report.summary.build_summary`.

    Returns
    -------
    dict[str, dict[str, bool | None]]
        A failed scenario maps to an empty dict.
    """
    return {id_: {name: q["ok"] for name, q in entry["quantities"].items()}
            for id_, entry in summary["scenarios"].items()}


def expected_verdicts(quick: bool, path: str | Path | None = None) -> Verdicts:
    """Return the expected verdicts of the quick or the full run.

    Parameters
    ----------
    quick : bool
        The reduced sizes (``True``) or the thesis sizes.
    path : str or Path, optional
        The expectations file; :data:`EXPECTED_PATH`, the one shipped with the package, by default.

    Returns
    -------
    dict[str, dict[str, bool | None]]
        Empty when the file has no expectations for that mode.
    """
    data = json.loads(Path(path or EXPECTED_PATH).read_text(encoding="utf-8"))
    return data.get("quick" if quick else "full", {})


def differences(expected: Verdicts, actual: Verdicts) -> list[str]:
    """Describe every verdict of ``actual`` that differs from ``expected``, one line each.

    Only the scenarios in ``actual`` are compared, so a run of a few scenarios is checked against
    their expectations alone.

    Parameters
    ----------
    expected, actual : dict[str, dict[str, bool | None]]
        As returned by :func:`expected_verdicts` and :func:`verdicts`.

    Returns
    -------
    list[str]
        ``"fig4.3: bit_speed_peak_frequency_hz: expected holds, got does not hold"``, and lines for
        quantities or scenarios present on one side only. Empty when everything agrees.
    """
    words = {True: "holds", False: "does not hold", None: "not judged"}
    lines = []
    for id_, quantities in actual.items():
        if id_ not in expected:
            lines.append(f"{id_}: no expected verdicts (a new scenario?)")
            continue
        wanted = expected[id_]
        if not quantities and wanted:
            lines.append(f"{id_}: failed, expected {len(wanted)} quantities")
            continue
        for name in sorted(wanted.keys() | quantities.keys()):
            if name not in quantities:
                lines.append(f"{id_}: {name}: expected {words[wanted[name]]}, got no such quantity")
            elif name not in wanted:
                lines.append(f"{id_}: {name}: not expected, got {words[quantities[name]]}")
            elif wanted[name] != quantities[name]:
                lines.append(f"{id_}: {name}: expected {words[wanted[name]]}, got {words[quantities[name]]}")
    return lines


def record(summary: Mapping[str, Any], path: str | Path | None = None) -> Path:
    """Write a run's verdicts as the expectations of its mode, keeping the other mode's and, of its
    mode, those of the scenarios it did not run.

    Parameters
    ----------
    summary : Mapping[str, Any]
        A summary.json document of a run of scenarios with their default configurations.
    path : str or Path, optional
        The expectations file; :data:`EXPECTED_PATH` by default.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        If a scenario of the run failed: a failure is not an expectation.
    """
    failed = [id_ for id_, entry in summary["scenarios"].items() if entry["status"] != "ok"]
    if failed:
        raise ValueError(f"scenarios: got failed runs of {', '.join(failed)}; allowed: a run where all finished")
    path = Path(path or EXPECTED_PATH)
    data = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}
    mode = "quick" if summary["quick"] else "full"
    data[mode] = {**data.get(mode, {}), **verdicts(summary)}
    path.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return path


def main(argv: list[str]) -> int:
    """``python -m rigdyn.report.verdicts SUMMARY.json``: record that run's verdicts."""
    if len(argv) != 1:
        print("usage: python -m rigdyn.report.verdicts SUMMARY.json", file=sys.stderr)
        return 2
    summary = json.loads(Path(argv[0]).read_text(encoding="utf-8"))
    path = record(summary)
    print(f"wrote the {'quick' if summary['quick'] else 'full'} run's verdicts to {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
