"""report.html: one self-contained page with every figure and the thesis-versus-reproduced tables.

The page is built from summary.json's document and the PNG files beside it, so it can be rebuilt from
an output folder alone. Figures are embedded as base64 data URIs and the CSS is inline: the file can
be mailed or archived as it is.
"""

from __future__ import annotations

import base64
import html
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = ["render_html", "write_html"]

_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 70em; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
tr.ok td.verdict { background: #d8f0d8; }
tr.bad td.verdict { background: #f6d0d0; font-weight: bold; }
tr.failed td { background: #f6d0d0; }
td.verdict.none { color: #777; }
.error { color: #a00; font-family: monospace; }
img { max-width: 100%; border: 1px solid #eee; }
"""


def render_html(summary: Mapping[str, Any], figures: Mapping[str, bytes]) -> str:
    """Render the report page.

    Parameters
    ----------
    summary : Mapping[str, Any]
        The summary.json document (:func:`rigdyn.report.summary.build_summary`).
    figures : Mapping[str, bytes]
        Scenario id to the PNG bytes of its figure; scenarios without one show none.

    Returns
    -------
    str
        The HTML document.
    """
    scenarios = summary["scenarios"]
    mode = "quick (reduced sizes)" if summary["quick"] else "full thesis sizes"
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8"><title>rigdyn report</title>',
        f"<style>{_CSS}</style></head><body>",
        "<h1>rigdyn: thesis figures reproduced</h1>",
        f"<p>rigdyn {_e(summary['rigdyn_version'])}, {mode}.</p>",
        _overview(scenarios),
    ]
    for id_, entry in scenarios.items():
        parts.append(_section(id_, entry, figures.get(id_)))
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def write_html(summary: Mapping[str, Any], out: str | Path) -> Path:
    """Write ``<out>/report.html``, embedding ``<out>/<id>.png`` for each scenario that has one.

    Parameters
    ----------
    summary : Mapping[str, Any]
        The summary.json document.
    out : str or Path
        The output folder holding the PNG files.

    Returns
    -------
    Path
        The path of report.html.
    """
    out = Path(out)
    figures = {
        id_: (out / f"{id_}.png").read_bytes()
        for id_, entry in summary["scenarios"].items()
        if entry["status"] == "ok" and (out / f"{id_}.png").is_file()
    }
    path = out / "report.html"
    partial = out / "report.html.partial"
    partial.write_text(render_html(summary, figures), encoding="utf-8")
    os.replace(partial, path)  # never a half-written report after an interrupt
    return path


def _overview(scenarios: Mapping[str, Any]) -> str:
    header = "".join(f"<th>{h}</th>" for h in ("scenario", "title", "status", "seconds", "holds"))
    rows = [f"<table><tr>{header}</tr>"]
    for id_, entry in scenarios.items():
        verdicts = [q["ok"] for q in entry["quantities"].values()]
        held = f"{sum(v is True for v in verdicts)} of {len(verdicts)}"
        flagged = entry["status"] != "ok" or False in verdicts
        rows.append(
            f'<tr class="{"failed" if entry["status"] != "ok" else ""}">'
            f'<td><a href="#{_e(id_)}">{_e(id_)}</a></td><td>{_e(entry["title"])}</td>'
            f'<td>{_e(entry["status"])}</td><td class="num">{entry["seconds"]:.1f}</td>'
            f'<td class="num">{held}{" &#10007;" if flagged else ""}</td></tr>'
        )
    rows.append("</table>")
    return "\n".join(rows)


def _section(id_: str, entry: Mapping[str, Any], png: bytes | None) -> str:
    parts = [f'<h2 id="{_e(id_)}">{_e(id_)}: {_e(entry["title"])}</h2>']
    if entry["status"] != "ok":
        parts.append(f'<p class="error">failed: {_e(entry.get("error", ""))}</p>')
    if png is not None:
        data = base64.b64encode(png).decode("ascii")
        parts.append(f'<img alt="{_e(id_)}" src="data:image/png;base64,{data}">')
    if entry["quantities"]:
        parts.append(_table(entry["quantities"]))
    return "\n".join(parts)


def _table(quantities: Mapping[str, Mapping[str, Any]]) -> str:
    rows = [
        "<table><tr><th>quantity</th><th>thesis</th><th>reproduced</th><th>unit</th>"
        "<th>tolerance</th><th>ok</th></tr>"
    ]
    for name, q in quantities.items():
        thesis = _e(q["claim"]) if q["thesis"] is None and "claim" in q else _number(q["thesis"])
        css, verdict = {True: ("ok", "ok"), False: ("bad", "not ok")}.get(q["ok"], ("", "n/a"))
        rows.append(
            f'<tr class="{css}"><td>{_e(name)}</td><td>{thesis}</td>'
            f'<td class="num">{_number(q["reproduced"])}</td><td>{_e(q["unit"])}</td>'
            f'<td class="num">{_number(q["tolerance"])}</td>'
            f'<td class="verdict{"" if css else " none"}">{verdict}</td></tr>'
        )
    rows.append("</table>")
    return "\n".join(rows)


def _number(value: float | None) -> str:
    return "&ndash;" if value is None else f"{value:.6g}"


def _e(text: object) -> str:
    return html.escape(str(text), quote=True)
