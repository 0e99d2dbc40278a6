"""Every registered scenario through `rigdyn reproduce`: verdicts as expected, none by construction.

The runs are the session fixtures ``quick_run`` and ``full_run`` of ``tests/conftest.py``.

A changed verdict fails ``test_verdicts_are_the_expected_ones`` with one line per quantity. After a
deliberate change, record the new expectations with ``python3 dev.py verdicts`` (and ``--full``) and
commit them with the change.
"""

from __future__ import annotations

import json
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from rigdyn.report.verdicts import differences, expected_verdicts, verdicts
from rigdyn.scenarios import registry


def test_every_registered_scenario_finishes(quick_run) -> None:
    _, summary = quick_run
    assert set(summary["scenarios"]) == {s.id for s in registry.all_scenarios()}
    failed = {id_: e["error"] for id_, e in summary["scenarios"].items() if e["status"] != "ok"}
    assert not failed, failed


def test_verdicts_are_the_expected_ones(quick_run) -> None:
    _, summary = quick_run
    changed = differences(expected_verdicts(quick=True), verdicts(summary))
    assert not changed, "verdicts changed (record them with `python3 dev.py verdicts` if meant):\n" + "\n".join(changed)


@pytest.mark.slow
def test_full_run_verdicts_are_the_expected_ones(full_run) -> None:
    _, summary = full_run
    changed = differences(expected_verdicts(quick=False), verdicts(summary))
    assert not changed, "verdicts changed (`python3 dev.py verdicts --full` if meant):\n" + "\n".join(changed)


def test_every_entry_says_what_it_is(quick_run) -> None:
    _, summary = quick_run
    for id_, entry in summary["scenarios"].items():
        for name, q in entry["quantities"].items():
            where = f"{id_}: {name}"
            assert q["basis"] in ("predicted", "calibrated", "derived", "not comparable", "claim", "reported"), where
            assert (q["tolerance"] is None) == (q["tolerance_reason"] is None), where
            if q["ok"] is False or q["basis"] in ("calibrated", "not comparable", "reported"):
                assert q["explanation"], where


# ---- no verdict by construction ---------------------------------------------------------------------

def _perturbations(values: np.ndarray) -> list[np.ndarray]:
    """Changes of one variable's data that a verdict computed from it should notice."""
    finite = values[np.isfinite(values)]
    scale = float(np.max(np.abs(finite))) if finite.size else 1.0
    out = [values * 0, values + (scale if scale > 0 else 1.0), values * 10, values * 0.1, -values,
           np.full_like(values, np.nan)]
    for axis, n in enumerate(values.shape):
        if n >= 2:  # one part against another: the later half along each axis, scaled and reversed
            later = values.copy()
            index = (slice(None),) * axis + (slice(n // 2, None),)
            later[index] = later[index] * 10 + scale
            ordered = np.sort(values, axis=axis)  # ordered along the axis, both ways
            out += [later, np.flip(values, axis), np.roll(values, n // 2, axis), ordered, np.flip(ordered, axis)]
        if 2 <= n <= 12:  # a dimension of labelled cases (runs, variants): the first one swapped with each
            for k in range(1, n):
                swapped = values.copy()
                first, other = (slice(None),) * axis + (0,), (slice(None),) * axis + (k,)
                swapped[first], swapped[other] = values[other], values[first]
                out.append(swapped)
    levels = np.unique(finite)
    if 1 < levels.size <= 8 and np.all(levels == np.round(levels)):  # a label: every level everywhere,
        out += [np.full_like(values, level) for level in levels]  # and one level read as another
        out += [np.where(values == a, b, values) for a in levels for b in levels if a != b]
    return out


def _variants(ds: xr.Dataset):
    """Datasets that differ from ``ds`` in one variable, coordinate or numeric attribute."""
    for name, var in ds.variables.items():
        values = var.values
        if values.dtype.kind not in "iufb" or values.size == 0:
            continue
        for changed in _perturbations(values.astype(float)):
            perturbed = ds.copy()
            if name in ds.coords:
                perturbed = perturbed.assign_coords({name: (var.dims, changed, var.attrs)})
            else:
                perturbed[name] = (var.dims, changed, var.attrs)
            yield perturbed
    for key, value in ds.attrs.items():
        if isinstance(value, (int, float, np.number)) and not isinstance(value, bool) and key != "seed":
            for changed in _perturbations(np.asarray(float(value))):
                yield ds.assign_attrs({key: float(changed)})


COMPARED = ("predicted", "calibrated", "derived")  # ok follows from the number: the number must follow the data


def _responds(before, after) -> bool:
    if before.basis in COMPARED:
        return not np.isclose(after.reproduced, before.reproduced, rtol=1e-12, atol=0.0, equal_nan=True)
    return after.ok != before.ok


def _responsive(scenario, ds: xr.Dataset, baseline: dict) -> set[str]:
    """The judged quantities that some perturbation of the Dataset changes: a claim's verdict flips, a
    compared quantity's reproduced number moves (its verdict is then computed from the thesis value)."""
    judged = {name for name, q in baseline.items() if q.ok is not None}
    moved: set[str] = set()
    for perturbed in _variants(ds):
        if judged <= moved:
            break
        try:
            result = scenario.metrics(perturbed)
        except Exception:  # a metric may reject nonsense data: that perturbation decides nothing
            continue
        moved |= {n for n in judged - moved if n in result and _responds(baseline[n], result[n])}
    return moved


@pytest.mark.parametrize("scenario_id", [s.id for s in registry.all_scenarios()])
def test_no_verdict_holds_by_construction(quick_run, scenario_id: str) -> None:
    """Every judged quantity depends on the data: some change of the Dataset changes it."""
    out, _ = quick_run
    scenario = registry.get(scenario_id)
    ds = xr.load_dataset(out / f"{scenario_id}.nc", engine="h5netcdf")
    baseline = scenario.metrics(ds)
    judged = {name for name, q in baseline.items() if q.ok is not None}
    stuck = judged - _responsive(scenario, ds, baseline)
    assert not stuck, f"{scenario_id}: no change of the data changes the verdict of {sorted(stuck)}"


# ---- the report as a reader sees it ----------------------------------------------------------------

class _Text(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.ids: set[str] = set()
        self.chunks: list[str] = []

    def handle_starttag(self, tag, attrs) -> None:
        self.ids |= {v for k, v in attrs if k == "id" and v}

    def handle_data(self, data) -> None:
        self.chunks.append(data)


def test_report_shows_the_counts_and_every_caveat(quick_run) -> None:
    out, summary = quick_run
    page = _Text()
    page.feed((out / "report.html").read_text(encoding="utf-8"))
    text = " ".join(" ".join(page.chunks).split())
    assert {"counts", "index"} <= page.ids
    for basis, tally in summary["counts"].items():
        assert basis in text
    for id_, entry in summary["scenarios"].items():
        for name, q in entry["quantities"].items():
            if q["explanation"]:
                assert " ".join(q["explanation"].split()) in text, f"{id_}: {name}: explanation not shown"
            if q["ok"] is False:
                assert "caveats" in page.ids


CHROMIUM = next((p for p in ("/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome")
                 if Path(p).is_file()), None)
_PROBE = """<script>
window.addEventListener("load", () => {
  const right = innerWidth + 0.5;
  const overflow = [...document.querySelectorAll("table")]
    .filter(t => t.getBoundingClientRect().right > right)
    .map(t => (t.id || t.className) + " to " + Math.round(t.getBoundingClientRect().right) + " px");
  const broken = [...document.images].filter(i => !i.complete || i.naturalWidth === 0).map(i => i.alt);
  document.body.setAttribute("data-probe", JSON.stringify({
    width: innerWidth, page: document.documentElement.scrollWidth, overflow, broken, images: document.images.length}));
});
</script>"""


def _layout(report: Path, width: int, tmp: Path) -> dict:
    """The report laid out by headless Chromium in a window ``width`` px wide: what overflows."""
    probe = tmp / f"probe-{width}.html"
    probe.write_text(report.read_text(encoding="utf-8").replace("</body>", _PROBE + "</body>"), encoding="utf-8")
    done = subprocess.run(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", f"--window-size={width},1200",
         "--virtual-time-budget=10000", "--dump-dom", probe.as_uri()],
        capture_output=True, text=True, timeout=300)
    marker = 'data-probe="'
    start = done.stdout.find(marker)
    assert start >= 0, f"Chromium laid out nothing: {done.stderr[-2000:]}"
    text = done.stdout[start + len(marker):]
    return json.loads(text[:text.index('"')].replace("&quot;", '"').replace("&amp;", "&"))


@pytest.mark.skipif(CHROMIUM is None, reason="no Chromium installed (.ci/run installs it where it can)")
@pytest.mark.parametrize("width", [800, 1400])
def test_report_fits_the_window_in_a_browser(quick_run, width: int, tmp_path: Path) -> None:
    out, summary = quick_run
    seen = _layout(out / "report.html", width, tmp_path)
    assert seen["width"] == width
    assert seen["overflow"] == [], f"tables wider than a {width} px window: {seen['overflow']}"
    assert seen["page"] <= width, f"the page scrolls sideways: {seen['page']} px in a {width} px window"
    assert seen["broken"] == [] and seen["images"] == sum(e["status"] == "ok" for e in summary["scenarios"].values())
