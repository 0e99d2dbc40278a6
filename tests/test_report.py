"""summary.json in the design's layout, and a self-contained report.html built from it."""

from __future__ import annotations

import base64
import io
import json
import math
import re
from pathlib import Path

import matplotlib.figure
import pytest

import rigdyn
from rigdyn.report import (
    build_summary,
    quantity_entry,
    render_html,
    scenario_entry,
    write_html,
    write_summary,
)
from rigdyn.scenarios.base import Quantity, git_sha

PEAK = Quantity(thesis=0.545, reproduced=0.546, unit="Hz", tolerance=0.02, basis="calibrated",
                tolerance_reason="printed to 3 decimals", explanation="J was chosen to hit it")
OFF = Quantity(thesis=1.0, reproduced=2.0, unit="m", tolerance=0.1, basis="predicted", tolerance_reason="a digit")
CLAIM = Quantity(thesis=None, reproduced=3.0, unit="1", tolerance=None, claim="period-3 <motion>", ok=True)


def _summary() -> dict:
    return build_summary(
        {
            "fig4.3": scenario_entry("Bit speed <spectrum>", 1.23456, {"bit_speed_peak_frequency_hz": PEAK}),
            "fig5.1": scenario_entry("Orbit", 0.5, {"offset_m": OFF, "periodicity": CLAIM}),
            "fig6.2": scenario_entry("Basins", 0.1, error="RuntimeError: diverged\n  at step 3"),
        },
        quick=True,
    )


def test_summary_has_exactly_the_design_layout() -> None:
    summary = json.loads(json.dumps(_summary()))
    assert summary["rigdyn_version"] == rigdyn.__version__ and summary["quick"] is True
    assert list(summary["scenarios"]) == ["fig4.3", "fig5.1", "fig6.2"]
    stamped = summary["scenarios"]["fig4.3"]
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\+00:00", stamped.pop("created"))
    assert stamped.pop("git_sha", None) in (None, git_sha())
    assert stamped == {
        "title": "Bit speed <spectrum>",
        "setup": "thesis setup",
        "seconds": 1.235,
        "status": "ok",
        "quantities": {
            "bit_speed_peak_frequency_hz": {
                "basis": "calibrated", "thesis": 0.545, "reproduced": 0.546, "unit": "Hz", "tolerance": 0.02,
                "tolerance_reason": "printed to 3 decimals", "ok": True, "explanation": "J was chosen to hit it",
            }
        },
    }
    assert summary["counts"]["calibrated"] == {"held": 1, "not held": 0, "not judged": 0}
    assert summary["counts"]["predicted"] == {"held": 0, "not held": 1, "not judged": 0}
    assert summary["counts"]["claim"] == {"held": 1, "not held": 0, "not judged": 0}


def test_a_claim_has_null_thesis_and_its_statement() -> None:
    assert quantity_entry(CLAIM) == {
        "basis": "claim", "thesis": None, "reproduced": 3.0, "unit": "1", "tolerance": None,
        "tolerance_reason": None, "ok": True, "explanation": None, "claim": "period-3 <motion>",
    }


def test_a_quantity_that_does_not_hold_says_why_or_unexplained() -> None:
    assert quantity_entry(OFF)["explanation"] == "unexplained"
    why = Quantity(1.0, 2.0, "m", 0.1, basis="derived", tolerance_reason="r", explanation="a thesis typo")
    assert quantity_entry(why)["explanation"] == "a thesis typo"


def test_a_failed_scenario_has_status_error_line_and_no_quantities() -> None:
    entry = {k: v for k, v in _summary()["scenarios"]["fig6.2"].items() if k not in ("created", "git_sha")}
    assert entry == {
        "title": "Basins", "seconds": 0.1, "status": "failed", "quantities": {}, "setup": "thesis setup",
        "error": "RuntimeError: diverged at step 3",
    }


def test_write_summary_is_strict_json_and_leaves_no_partial_file(tmp_path: Path) -> None:
    nan = Quantity(thesis=1.0, reproduced=math.nan, unit="m", tolerance=0.1, basis="predicted", tolerance_reason="r")
    summary = build_summary({"a": scenario_entry("A", 1.0, {"x": nan})}, quick=False)
    path = write_summary(summary, tmp_path / "summary.json")
    text = path.read_text(encoding="utf-8")
    assert "NaN" not in text
    assert json.loads(text)["scenarios"]["a"]["quantities"]["x"] == {
        "basis": "predicted", "thesis": 1.0, "reproduced": None, "unit": "m", "tolerance": 0.1,
        "tolerance_reason": "r", "ok": False, "explanation": "unexplained",
    }
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


def _png() -> bytes:
    figure = matplotlib.figure.Figure(figsize=(1, 1))
    figure.add_subplot().plot([0, 1], [1, 0])
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png")
    return buffer.getvalue()


def test_html_is_self_contained_and_marks_each_verdict() -> None:
    png = _png()
    page = render_html(_summary(), {"fig4.3": png})
    assert page.startswith("<!DOCTYPE html>")
    # No external asset: no links, scripts or remote images.
    assert not re.search(r"<link|<script|src=\"(?!data:)|https?://", page)
    embedded = re.findall(r'src="data:image/png;base64,([^"]+)"', page)
    assert [base64.b64decode(e) for e in embedded] == [png]
    assert '<tr class="ok" data-basis="calibrated"><td>bit_speed_peak_frequency_hz</td>' in page
    assert '<tr class="bad" data-basis="predicted"><td>offset_m</td>' in page
    assert "does not hold" in page and 'id="counts"' in page
    assert "J was chosen to hit it" in page  # the calibration says what it is
    caveats = page[page.index('id="caveats"'):page.index('id="index"')]
    assert "offset_m" in caveats and "unexplained" in caveats and "bit_speed_peak" not in caveats
    assert "period-3 &lt;motion&gt;" in page and "<motion>" not in page  # text is escaped
    assert "failed: RuntimeError: diverged at step 3" in page
    assert "<td>1.2</td>" in page.replace(' class="num"', "")  # run time in the overview


def test_write_html_embeds_the_pngs_beside_it(tmp_path: Path) -> None:
    png = _png()
    (tmp_path / "fig4.3.png").write_bytes(png)
    (tmp_path / "fig6.2.png").write_bytes(b"stale figure of a failed run")
    path = write_html(_summary(), tmp_path)
    assert path == tmp_path / "report.html"
    page = path.read_text(encoding="utf-8")
    assert base64.b64encode(png).decode() in page
    assert base64.b64encode(b"stale figure of a failed run").decode() not in page
    assert not (tmp_path / "report.html.partial").exists()


@pytest.mark.parametrize("quick", [True, False])
def test_html_says_which_sizes_were_run(quick: bool) -> None:
    page = render_html(build_summary({}, quick=quick), {})
    assert ("quick (reduced sizes)" in page) is quick


def test_a_changed_config_keeps_the_comparisons_of_the_setup_it_selects() -> None:
    own = Quantity(77.82, 87.77, "rad/s", 0.64, basis="predicted", tolerance_reason="the rig's step",
                   explanation="a model limit", of_config=True)
    entry = scenario_entry("Rotor", 1.0, {"experiment_no_impact_to_rad_s": own, "offset_m": OFF},
                           changed=["experiment"])
    kept, dropped = entry["quantities"]["experiment_no_impact_to_rad_s"], entry["quantities"]["offset_m"]
    assert kept["thesis"] == 77.82 and kept["ok"] is False and kept["of_config"] is True
    assert dropped["thesis"] is None and dropped["ok"] is None
