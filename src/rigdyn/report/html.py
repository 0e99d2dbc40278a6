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

from rigdyn.report.summary import verdict_counts

__all__ = ["render_html", "write_html"]

_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 70em; padding: 0 1em; color: #222; }
.scroll { overflow-x: auto; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; max-width: 100%; }
table#caveats, table.quantities { width: 100%; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; vertical-align: top; }
td { overflow-wrap: anywhere; }
th, td.basis { white-space: nowrap; overflow-wrap: normal; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.text { width: 45%; }
tr.words td { border-top: none; padding: 0 0.6em 0.5em 1.5em; color: #333; font-size: 0.92em; }
tr.ok td.verdict { background: #d8f0d8; }
tr.bad td.verdict { background: #f6d0d0; font-weight: bold; }
tr.failed td { background: #f6d0d0; }
td.verdict.none { color: #555; background: #eee; }
.reason { color: #555; font-size: 0.85em; }
.error { color: #a00; font-family: monospace; }
.setup { background: #fff6d6; padding: 0.4em 0.6em; }
.stamp { color: #666; font-size: 0.9em; }
img { max-width: 100%; border: 1px solid #eee; }
"""

# What each basis means, shown beside the counts so that a reader needs nothing else.
_BASIS_MEANING = {
    "predicted": "an independent model output compared with a thesis number",
    "calibrated": "a model input was chosen to hit this number: its provenance, not evidence",
    "derived": "arithmetic on the thesis' own tables",
    "not comparable": "the model against an experiment it does not represent: not judged",
    "claim": "a thesis statement checked by a predicate that can fail on the data",
    "reported": "a number with no check",
}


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
        The HTML document: the counts per basis, what does not hold with its explanation, an index
        of the scenarios, then each scenario's figure and table.
    """
    scenarios = summary["scenarios"]
    mode = "quick (reduced sizes)" if summary["quick"] else "thesis sizes"
    commit = f" (commit {_e(summary['git_sha'][:12])})" if summary.get("git_sha") else ""
    total = sum(entry["seconds"] for entry in scenarios.values())
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1"><title>rigdyn report</title>',
        f"<style>{_CSS}</style></head><body>",
        "<h1>rigdyn: thesis figures reproduced</h1>",
        f"<p>rigdyn {_e(summary['rigdyn_version'])}{commit}, {mode}; written {_e(summary.get('created', ''))}, "
        f"{total:.0f} s of scenario time.</p>",
        _counts(verdict_counts(scenarios)),
        _caveats(scenarios),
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


def _counts(counts: Mapping[str, Mapping[str, int]]) -> str:
    rows = ['<div class="scroll"><table id="counts"><tr><th>basis</th><th>held</th><th>not held</th>'
            "<th>not judged</th><th>what it is</th></tr>"]
    for basis, tally in counts.items():
        cells = "".join(f'<td class="num">{tally[k]}</td>' for k in ("held", "not held", "not judged"))
        rows.append(f'<tr data-basis="{_e(basis)}"><td class="basis">{_e(basis)}</td>{cells}'
                    f"<td>{_e(_BASIS_MEANING[basis])}</td></tr>")
    rows.append("</table></div>")
    return "\n".join(rows)


def _caveats(scenarios: Mapping[str, Any]) -> str:
    """Every quantity that does not hold, and every failed scenario, with its explanation."""
    rows = []
    for id_, entry in scenarios.items():
        if entry["status"] != "ok":
            rows.append(f'<tr class="failed"><td><a href="#{_e(id_)}">{_e(id_)}</a></td><td>(scenario)</td>'
                        f'<td>failed</td><td class="text">{_e(entry.get("error", ""))}</td></tr>')
        for name, q in entry["quantities"].items():
            if q["ok"] is False:
                rows.append(f'<tr class="bad"><td><a href="#{_e(id_)}">{_e(id_)}</a></td><td>{_e(name)}</td>'
                            f'<td class="basis">{_e(q["basis"])}</td><td class="text">{_e(q["explanation"])}</td></tr>')
    if not rows:
        return "<p>Every judged quantity holds.</p>"
    return "\n".join([
        "<h2>What does not hold, and why</h2>",
        '<div class="scroll"><table id="caveats"><tr><th>scenario</th><th>quantity</th><th>basis</th>'
        "<th>explanation</th></tr>", *rows, "</table></div>"])


def _overview(scenarios: Mapping[str, Any]) -> str:
    header = "".join(f"<th>{h}</th>" for h in ("scenario", "title", "status", "seconds", "held / judged"))
    rows = [f'<h2>Scenarios</h2><div class="scroll"><table id="index"><tr>{header}</tr>']
    for id_, entry in scenarios.items():
        verdicts = [q["ok"] for q in entry["quantities"].values() if q["ok"] is not None]
        held = f"{sum(verdicts)} of {len(verdicts)}"
        flagged = entry["status"] != "ok" or False in verdicts
        css = "failed" if entry["status"] != "ok" else ("bad" if flagged else "ok")
        rows.append(
            f'<tr class="{css}">'
            f'<td><a href="#{_e(id_)}">{_e(id_)}</a></td><td>{_e(entry["title"])}</td>'
            f'<td>{_e(entry["status"])}</td><td class="num">{entry["seconds"]:.1f}</td>'
            f'<td class="num verdict">{held}{" &#10007;" if flagged else ""}</td></tr>'
        )
    rows.append("</table></div>")
    return "\n".join(rows)


def _section(id_: str, entry: Mapping[str, Any], png: bytes | None) -> str:
    parts = [f'<h2 id="{_e(id_)}">{_e(id_)}: {_e(entry["title"])}</h2>']
    if entry.get("changed"):
        selected = any(q.get("of_config") for q in entry["quantities"].values())
        parts.append(f'<p class="setup">Your configuration: changed {_e(", ".join(entry["changed"]))}. The thesis '
                     "numbers of the default setup are not shown or compared here"
                     + ("; those of the thesis setup this configuration selects are." if selected else ".") + "</p>")
    stamp = [entry.get("created", ""), f"commit {entry['git_sha'][:12]}" if entry.get("git_sha") else "",
             f"config {entry['config_hash'][:12]}" if entry.get("config_hash") else ""]
    if any(stamp):
        parts.append(f'<p class="stamp">{_e(", ".join(w for w in stamp if w))}; {entry["seconds"]:.1f} s</p>')
    if entry["status"] != "ok":
        parts.append(f'<p class="error">failed: {_e(entry.get("error", ""))}</p>')
    if png is not None:
        data = base64.b64encode(png).decode("ascii")
        parts.append(f'<img alt="{_e(id_)}" src="data:image/png;base64,{data}">')
    if entry["quantities"]:
        parts.append(_table(entry["quantities"]))
    return "\n".join(parts)


def _table(quantities: Mapping[str, Mapping[str, Any]]) -> str:
    """One row of numbers per quantity, and below it, across the table, what it states and why."""
    rows = [
        '<div class="scroll"><table class="quantities"><tr><th>quantity</th><th>basis</th><th>thesis</th>'
        "<th>reproduced</th><th>unit</th><th>tolerance</th><th>verdict</th></tr>"
    ]
    for name, q in quantities.items():
        css, verdict = {True: ("ok", "holds"), False: ("bad", "does not hold")}.get(q["ok"], ("", "not judged"))
        words = [f"<b>claim:</b> {_e(q['claim'])}"] if q.get("claim") else []
        if q.get("explanation"):
            words.append(f'<span class="explanation">{_e(q["explanation"])}</span>')
        if q.get("tolerance_reason"):
            words.append(f'<span class="reason">tolerance: {_e(q["tolerance_reason"])}</span>')
        rows.append(
            f'<tr class="{css}" data-basis="{_e(q["basis"])}"><td>{_e(name)}</td><td class="basis">{_e(q["basis"])}</td>'
            f'<td class="num">{_number(q["thesis"])}</td>'
            f'<td class="num">{_number(q["reproduced"])}</td><td>{_e(q["unit"])}</td>'
            f'<td class="num">{_number(q["tolerance"])}</td>'
            f'<td class="verdict{"" if css else " none"}">{verdict}</td></tr>'
        )
        if words:
            rows.append(f'<tr class="words"><td colspan="7">{"<br>".join(words)}</td></tr>')
    rows.append("</table></div>")
    return "\n".join(rows)


def _number(value: float | None) -> str:
    return "&ndash;" if value is None else f"{value:.6g}"


def _e(text: object) -> str:
    return html.escape(str(text), quote=True)
