"""Reports of a reproduction run: summary.json (numbers) and report.html (figures and tables)."""

from rigdyn.report.html import render_html, write_html
from rigdyn.report.summary import build_summary, quantity_entry, scenario_entry, write_summary

__all__ = [
    "build_summary",
    "quantity_entry",
    "render_html",
    "scenario_entry",
    "write_html",
    "write_summary",
]
