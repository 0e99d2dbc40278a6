"""The files of an identification: ``<kind>.json``, ``<kind>.nc``, ``<kind>.png`` and ``<kind>.toml``.

* ``.json``: estimates with standard errors and units, covariance and correlation, a residual summary
  of each fit, the fit settings, the warnings, the config snippet and the provenance (input files with
  their SHA-256, rigdyn version, date, command line). Non-finite numbers are written as ``null``.
* ``.nc``: the overlay (measured and modelled series, residuals) with units on every variable.
* ``.png``: measured against model and the residuals. A fit with warnings is drawn dashed, labelled
  "not identified", with the warnings in the title: never as a plain result.
* ``.toml``: the snippet ``rigdyn run`` takes (``scenario = "<id>"`` and the fields in the scenario
  config's names). For a fit with warnings every line is commented out, under the warnings, so that
  it cannot be run by accident.

Everything is prepared in memory first and written at the end, so a failure while preparing writes
nothing.
"""

from __future__ import annotations

import datetime
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from rigdyn.identify.records import sha256
from rigdyn.identify.result import Identification

__all__ = ["identification_json", "toml_snippet", "draw", "write_identification"]


def _finite(value: Any) -> Any:
    """JSON-safe: numpy scalars to Python, non-finite floats to None, recursively."""
    if isinstance(value, Mapping):
        return {str(k): _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, np.ndarray):
        return _finite(value.tolist())
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, (np.bool_,)):
        return bool(value)
    return value


def identification_json(ident: Identification, inputs: Sequence[str | Path], command: str | None = None) -> dict:
    """The content of ``<kind>.json`` (see the module docstring)."""
    from rigdyn import __version__

    estimates = {}
    for name, value, error, unit in zip(ident.names, ident.values, ident.stderr, ident.units):
        relative = abs(error / value) if value != 0 and math.isfinite(error) else math.inf
        estimates[name] = {"value": value, "stderr": error, "unit": unit, "relative_stderr": relative}
    d = np.sqrt(np.abs(np.diag(ident.covariance)))
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = ident.covariance / np.outer(d, d)
    fits = []
    for fit in ident.fits or (ident.fit,):
        r = np.asarray(fit.residuals, dtype=float)
        fits.append({"parameters": list(fit.names), "points": int(r.size), "dof": fit.dof, "rss": fit.rss,
                     "rms_residual": float(np.sqrt(np.mean(r ** 2))) if r.size else math.nan,
                     "max_abs_residual": float(np.max(np.abs(r))) if r.size else math.nan,
                     "converged": fit.success, "solver_message": fit.message, "evaluations": fit.nfev})
    return _finite({
        "kind": ident.kind, "identified": ident.ok, "warnings": list(ident.warnings), "estimates": estimates,
        "names": list(ident.names), "covariance": ident.covariance, "correlation": correlation,
        "residuals": fits, "settings": dict(ident.settings), "config": dict(ident.config),
        "provenance": {"inputs": [{"path": str(p), "sha256": sha256(p)} for p in inputs],
                       "rigdyn_version": __version__,
                       "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                       "command": command},
    })


# --- TOML ----------------------------------------------------------------------------------------

def _toml_value(value: Any) -> str:
    if value is None:
        return '"none"'
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        if not math.isfinite(value):
            return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
        return repr(float(value))
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {type(value).__name__}")


def _is_table_list(value: Any) -> bool:
    return isinstance(value, (list, tuple)) and bool(value) and all(isinstance(v, Mapping) for v in value)


def _toml_lines(table: Mapping[str, Any], path: tuple[str, ...] = ()) -> list[str]:
    lines, nested, lists = [], [], []
    for key, value in table.items():
        if isinstance(value, Mapping):
            nested.append((key, value))
        elif _is_table_list(value):
            lists.append((key, value))
        else:
            lines.append(f"{key} = {_toml_value(value)}")
    for key, value in nested:
        lines += ["", f"[{'.'.join(path + (key,))}]"] + _toml_lines(value, path + (key,))
    for key, items in lists:
        for item in items:
            lines += ["", f"[[{'.'.join(path + (key,))}]]"] + _toml_lines(item, path + (key,))
    return lines


def toml_snippet(ident: Identification) -> str:
    """The content of ``<kind>.toml``: the config snippet, commented out under the warnings if any."""
    config = dict(ident.config)
    note = config.pop("note", None)
    head = [f"# rigdyn fit {ident.kind}: the fitted values in the names of the scenario's config."]
    if note:
        head.append(f"# {note}")
    if "scenario" not in config:
        head.append("# No scenario takes these values: they are listed for reference only.")
        return "\n".join(head + [f"# {line}" if line else "#" for line in _toml_lines(config)]) + "\n"
    body = _toml_lines(config)
    if ident.warnings:
        head += ["# NOT IDENTIFIED: some estimates must not be used as results, so every line below is",
                 "# commented out. Fix the data or the fit (see the warnings), or uncomment knowingly:"]
        head += [f"#   - {w}" for w in ident.warnings]
        body = [f"# {line}" if line else "#" for line in body]
    else:
        head.append("# Run it with: rigdyn run <this file>")
    return "\n".join(head + [""] + body) + "\n"


# --- figure --------------------------------------------------------------------------------------

_NOT_IDENTIFIED = "not identified"


def draw(ident: Identification):
    """Measured against model and the residuals, as a matplotlib Figure (no pyplot)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, 5.2))
    top, bottom = fig.subplots(2, 1, gridspec_kw={"height_ratios": [3, 1.3]})
    ov = ident.overlay
    if ident.kind == "torque-law":
        _draw_torque_law(ov, top, bottom)
    elif ident.kind == "motor-torque":
        _draw_motor_torque(ov, top, bottom, ident.ok)
    else:
        _draw_series(ov, top, bottom, ident.ok)
    title = f"rigdyn fit {ident.kind}"
    if ident.warnings:
        title += f": NOT IDENTIFIED ({len(ident.warnings)} warning{'s' * (len(ident.warnings) > 1)}, see the .json)"
        fig.text(0.01, 0.005, "\n".join(w[:150] for w in ident.warnings[:3]), fontsize=5.5, color="C3", va="bottom")
    top.set_title(title, fontsize=9, color="C3" if ident.warnings else "black")
    top.legend(fontsize=6.5, frameon=False)
    fig.tight_layout(rect=(0, 0.06 if ident.warnings else 0, 1, 1))
    return fig


def _label(var: xr.DataArray) -> str:
    return f"{var.attrs.get('long_name', var.name)} [{var.attrs.get('units', '?')}]"


def _role(name: str, role: str) -> bool:
    """``measured``, ``model_two_point`` or ``bit_speed_measured``: the variable's role in the overlay."""
    return name.startswith(role) or name.endswith(f"_{role}")


def _draw_series(ov: xr.Dataset, top, bottom, ok: bool) -> None:
    x = ov["time"] if "time" in ov.coords else ov[next(iter(ov.dims))]
    style = "-" if ok else "--"
    suffix = "" if ok else f" ({_NOT_IDENTIFIED})"
    on_x = [str(n) for n in ov.data_vars if ov[n].dims == x.dims]
    measured = [n for n in on_x if _role(n, "measured")]
    models = [n for n in on_x if _role(n, "model")]
    residuals = [n for n in on_x if _role(n, "residual")]
    for n in measured:
        top.plot(x, ov[n], ".", ms=2, color="0.45", label=str(ov[n].attrs.get("long_name", n)))
    for i, n in enumerate(models):
        top.plot(x, ov[n], style, lw=1.1, color=f"C{i}", label=str(ov[n].attrs.get("long_name", n)) + suffix)
    if not measured and not models:  # an overlay of another shape: every series on the time axis
        for i, n in enumerate(v for v in on_x if v not in residuals):
            top.plot(x, ov[n], style, lw=1.0, color=f"C{i}", label=n)
    first = (measured + models + on_x)[:1]
    if first:
        top.set_ylabel(f"[{ov[first[0]].attrs.get('units', '?')}]")
    for i, n in enumerate(residuals):
        bottom.plot(x, ov[n], ".", ms=2, color=f"C{i}" if len(residuals) > 1 else ("0.3" if ok else "C3"),
                    label=n if len(residuals) > 1 else None)
    if residuals:
        bottom.axhline(0.0, color="0.6", lw=0.6)
        bottom.set_ylabel(f"residual [{ov[residuals[0]].attrs.get('units', '?')}]", fontsize=8)
        if len(residuals) > 1:
            bottom.legend(fontsize=6, frameon=False)
    bottom.set_xlabel(_label(x))


def _draw_torque_law(ov: xr.Dataset, top, bottom) -> None:
    rpm = 30.0 / math.pi
    for i, label in enumerate(ov["level"].values):
        rows = ov["row_level"].values == i
        ok = bool(ov["level_ok"].values[i])
        color = f"C{i % 10}"
        top.plot(ov["bit_speed"].values[rows] * rpm, ov["tob"].values[rows], "o", ms=3.5, color=color,
                 label=f"measured {label}")
        top.plot(ov["speed"].values * rpm, ov["curve"].values[i], "-" if ok else "--", lw=1.2 if ok else 0.9,
                 color=color, label=f"Eq. 3.1 fit {label}" + ("" if ok else f" ({_NOT_IDENTIFIED})"))
        bottom.plot(ov["bit_speed"].values[rows] * rpm, ov["residual"].values[rows], "o", ms=3, color=color,
                    mfc="none" if not ok else color)
    top.set_ylabel("TOB [N m]")
    bottom.axhline(0.0, color="0.6", lw=0.6)
    bottom.set(xlabel="bit speed [rpm]", ylabel="residual [N m]")


def _draw_motor_torque(ov: xr.Dataset, top, bottom, ok: bool) -> None:
    for i, label in enumerate(ov["group"].values):
        rows = ov["row_group"].values == i
        good = bool(ov["group_ok"].values[i])
        color = f"C{i % 10}"
        w = ov["speed"].values[rows]
        top.plot(w, ov["measured"].values[rows], "o", color=color, label=f"measured {label}")
        grid = np.linspace(0.0, max(w.max() * 1.1, 1e-9), 50)
        top.plot(grid, ov["group_motor_torque"].values[i] - ov["group_damping"].values[i] * grid,
                 "-" if good else "--", color=color, lw=1.0,
                 label=f"T_t - c_t w, T_t = {ov['group_motor_torque'].values[i]:.2f} N m"
                       + ("" if good else f" ({_NOT_IDENTIFIED})"))
        bottom.plot(w, ov["residual"].values[rows], "o", color=color)
    top.set(xlabel="steady speed [rad/s]", ylabel="TOB [N m]")
    bottom.axhline(0.0, color="0.6", lw=0.6)
    bottom.set(xlabel="steady speed [rad/s]", ylabel="residual [N m]")


# --- all files -----------------------------------------------------------------------------------

def write_identification(ident: Identification, out: str | Path, inputs: Sequence[str | Path],
                         command: str | None = None) -> dict[str, Path]:
    """Write ``<kind>.json``, ``.nc``, ``.png`` and ``.toml`` into ``out`` (created if needed).

    Parameters
    ----------
    ident : Identification
        The result.
    out : str or Path
        Folder.
    inputs : sequence of path
        The input files (their SHA-256 goes into the provenance).
    command : str, optional
        The command line, for the provenance.

    Returns
    -------
    dict
        Suffix -> path of each file written.
    """
    out = Path(out)
    content = identification_json(ident, inputs, command)
    text = json.dumps(content, indent=2, allow_nan=False) + "\n"
    snippet = toml_snippet(ident)
    overlay = ident.overlay.copy()
    for name, var in overlay.variables.items():
        missing = [a for a in ("units", "long_name") if a not in var.attrs]
        if missing:
            raise ValueError(f"overlay variable {name} has no {' or '.join(missing)}")
    overlay.attrs = {"kind": ident.kind, "identified": int(ident.ok), "warnings": "\n".join(ident.warnings),
                     "estimates": json.dumps(content["estimates"]), "provenance": json.dumps(content["provenance"]),
                     "settings": json.dumps(content["settings"])}
    figure = draw(ident)
    out.mkdir(parents=True, exist_ok=True)
    paths = {suffix: out / f"{ident.kind}{suffix}" for suffix in (".json", ".nc", ".png", ".toml")}
    paths[".json"].write_text(text, encoding="utf-8")
    overlay.to_netcdf(paths[".nc"], engine="h5netcdf")
    figure.savefig(paths[".png"], dpi=110)
    paths[".toml"].write_text(snippet, encoding="utf-8")
    return paths
