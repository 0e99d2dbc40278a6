"""Every scenario figure drawn from its quick-run Dataset: units on the axes, titles inside the figure, and
titles that follow the configuration the Dataset was made with.

The Datasets are the NetCDF files of the quick reproduce (``rigdyn-out/quick``, or ``RIGDYN_QUICK_OUT``),
which the session's ``quick_run`` fixture makes first; a scenario whose file is missing (it failed) is
skipped.
"""

from __future__ import annotations

import functools
import json
import os
import re
from pathlib import Path

import pytest
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg

from rigdyn.scenarios import registry
from rigdyn.scenarios._index import SCENARIOS

ROOT = Path(__file__).resolve().parents[1]
QUICK = Path(os.environ.get("RIGDYN_QUICK_OUT", ROOT / "rigdyn-out" / "quick"))
UNIT = re.compile(r"\[[^\]]+\]")  # a bracketed unit: [rad/s], [1]
THESIS_NAME = re.compile(r"\b(Figs?|Tables?)\.? ?\d")  # "Fig. 4.8", "Figs 6.16", "Table 4.2"


@pytest.fixture(autouse=True, scope="module")
def _quick_datasets(quick_run) -> None:
    """The quick reproduce runs (once per session) before any figure is drawn from its files."""


def _dataset(id_: str) -> xr.Dataset:
    path = QUICK / f"{id_}.nc"
    if not path.is_file():
        pytest.skip(f"no quick-run Dataset {path}")
    with xr.open_dataset(path) as ds:
        return ds.load()


@functools.cache
def _quick_figure(id_: str):
    """The figure of the quick-run Dataset, drawn once for the checks that only read it."""
    return _drawn(id_, _dataset(id_))


def _drawn(id_: str, ds: xr.Dataset):
    fig = registry.get(id_).plot(ds)
    if not hasattr(fig.canvas, "get_renderer"):  # a Figure made without pyplot has a bare canvas
        FigureCanvasAgg(fig)
    fig.canvas.draw()
    return fig


def _titles(fig) -> list:
    texts = [t for ax in fig.axes for t in (ax.title, ax._left_title, ax._right_title)]
    if fig._suptitle is not None:
        texts.append(fig._suptitle)
    return [t for t in texts if t.get_visible() and t.get_text()]


def _with_config(ds: xr.Dataset, path: tuple[str, ...], value) -> xr.Dataset:
    config = json.loads(ds.attrs["config"])
    table = config
    for key in path[:-1]:
        table = table[key]
    table[path[-1]] = value
    changed = ds.copy()
    changed.attrs = {**ds.attrs, "config": json.dumps(config)}
    return changed


@pytest.mark.parametrize("id_", [id_ for id_, _, _ in SCENARIOS])
def test_every_axis_names_its_quantity_and_unit(id_: str) -> None:
    fig = _quick_figure(id_)
    bare = []
    for i, ax in enumerate(fig.axes):
        if ax.get_label() == "<colorbar>" or not (ax.lines or ax.collections):
            continue  # colour bars, images, tables and legend or text panels
        for axis, label in (("x", ax.get_xlabel()), ("y", ax.get_ylabel())):
            if not UNIT.search(label):
                bare.append(f"axes {i} ({ax.get_title()!r}): {axis} label {label!r}")
    assert not bare, f"{id_}: axes without a bracketed unit:\n" + "\n".join(bare)


@pytest.mark.parametrize("id_", [id_ for id_, _, _ in SCENARIOS])
def test_titles_lie_inside_the_figure(id_: str) -> None:
    fig = _quick_figure(id_)
    box, renderer = fig.bbox, fig.canvas.get_renderer()
    outside = []
    for text in _titles(fig):
        e = text.get_window_extent(renderer)
        if e.x0 < box.x0 - 1 or e.x1 > box.x1 + 1 or e.y0 < box.y0 - 1 or e.y1 > box.y1 + 1:
            outside.append(f"{text.get_text()!r}: {e.bounds} outside {box.bounds}")
    assert not outside, f"{id_}: titles clipped:\n" + "\n".join(outside)


@pytest.mark.parametrize("id_", [id_ for id_, _, _ in SCENARIOS])
def test_a_thesis_setup_is_not_called_yours(id_: str) -> None:
    fig = _quick_figure(id_)
    assert not [t.get_text() for t in _titles(fig) if "your configuration" in t.get_text()]


@pytest.mark.parametrize(("id_", "path", "value", "shown"), [
    ("fig4.8", ("motor_torque_nm",), 45.0, "T_t = 45 N m"),
    ("fig4.21", ("controller", "target_speed_rad_s"), 4.0, "w_d = 4 rad/s"),
    ("table4.2", ("synthetic_torque_nm",), 30.0, "= 30 N m"),
    ("fig6.9", ("low_frequency_hz",), 1.5, "2.5 -> 1.5 -> 2.5 Hz"),
])
def test_a_changed_config_is_titled_as_yours(id_: str, path: tuple[str, ...], value: float, shown: str) -> None:
    ds = _dataset(id_)
    thesis = [t.get_text() for t in _titles(_quick_figure(id_))]
    assert any(THESIS_NAME.search(t) for t in thesis), f"{id_}: the thesis setup's titles name no figure: {thesis}"
    fig = _drawn(id_, _with_config(ds, path, value))
    titles = [t.get_text() for t in _titles(fig)]
    claims = [t for t in titles if THESIS_NAME.search(t)]
    assert not claims, f"{id_}: a changed config still titled as the thesis figure: {claims}"
    assert any("your configuration" in t for t in titles), titles
    assert any(shown in t for t in titles), f"{id_}: no title shows the changed value {shown!r}: {titles}"
    legend = [line.get_label() for ax in fig.axes for line in ax.lines]
    assert not [label for label in legend if "thesis" in label.lower()], f"{id_}: thesis values drawn: {legend}"


def test_thesis_windows_only_on_a_thesis_setup() -> None:
    ds = _dataset("table5.3")
    spans = len(_quick_figure("table5.3").axes[0].patches)
    changed = json.loads(ds.attrs["config"])["segments"]
    changed[0][1] += 1.0  # the first segment ends 1 rad/s later
    fig = _drawn("table5.3", _with_config(ds, ("segments",), changed))
    assert spans > 0 and len(fig.axes[0].patches) == 0
    assert "grey" not in fig.axes[0].get_title()
