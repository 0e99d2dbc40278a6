"""Measured records read from a user's files, checked and converted to SI at the edge.

Two formats (``docs/fit.md``):

* **CSV**: ``#`` lines are comments (provenance, the truth of a synthetic record), the first other line
  is the header, one column per quantity written ``name [unit]``, e.g.
  ``time [s],motor_speed [rad/s],command [%]``; every cell a number.
* **NetCDF** (``.nc``): one-dimensional variables, each with a ``units`` attribute.

A record with a column ``time`` is a time series: ``time`` becomes the coordinate and must increase
strictly. Any other record is a table whose rows lie along a ``row`` dimension. Values are converted
to SI (rpm to rad/s, % to a fraction, kN to N, ms to s, ...) and each variable keeps its SI unit in
``units`` and the unit written in the file in ``source_unit``. A unit that is missing, unknown, or not
a unit of the quantity a procedure asks for is an error, never a guess; so are non-numbers, NaN,
empty cells and a time that repeats or goes back. Every error is a :class:`~rigdyn.errors.ConfigError`
naming the file, the column and the line.
"""

from __future__ import annotations

import csv
import hashlib
import io
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from rigdyn.errors import ConfigError

__all__ = ["UNITS", "DIMENSIONS", "cut_window", "read_record", "require", "to_si", "sha256"]

# unit as written -> (SI unit, factor): value_SI = factor * value
UNITS: dict[str, tuple[str, float]] = {
    # time
    "s": ("s", 1.0), "ms": ("s", 1e-3), "us": ("s", 1e-6), "min": ("s", 60.0), "h": ("s", 3600.0),
    # angle
    "rad": ("rad", 1.0), "mrad": ("rad", 1e-3), "deg": ("rad", math.pi / 180.0), "rev": ("rad", 2 * math.pi),
    # angular speed
    "rad/s": ("rad/s", 1.0), "rpm": ("rad/s", math.pi / 30.0), "rev/min": ("rad/s", math.pi / 30.0),
    "rev/s": ("rad/s", 2 * math.pi), "deg/s": ("rad/s", math.pi / 180.0),
    # frequency
    "Hz": ("Hz", 1.0), "kHz": ("Hz", 1e3), "1/s": ("1/s", 1.0),
    # length, speed, acceleration
    "m": ("m", 1.0), "cm": ("m", 1e-2), "mm": ("m", 1e-3), "um": ("m", 1e-6), "in": ("m", 0.0254),
    "m/s": ("m/s", 1.0), "mm/s": ("m/s", 1e-3), "m/s^2": ("m/s^2", 1.0), "mm/s^2": ("m/s^2", 1e-3),
    # force, torque
    "N": ("N", 1.0), "kN": ("N", 1e3), "N m": ("N m", 1.0), "kN m": ("N m", 1e3), "N mm": ("N m", 1e-3),
    # mass, inertia
    "kg": ("kg", 1.0), "g": ("kg", 1e-3), "kg m^2": ("kg m^2", 1.0), "g cm^2": ("kg m^2", 1e-7),
    # stiffness, damping
    "N/m": ("N/m", 1.0), "kN/m": ("N/m", 1e3), "N/mm": ("N/m", 1e3), "N m/rad": ("N m/rad", 1.0),
    "N s/m": ("N s/m", 1.0), "N m s/rad": ("N m s/rad", 1.0),
    # signals, ratios
    "V": ("V", 1.0), "mV": ("V", 1e-3), "%": ("1", 1e-2), "1": ("1", 1.0),
}

# other spellings of the same unit, matched exactly (case included: "MV" is not "mV", "nm" is a
# nanometre and so is not read as a newton metre)
_ALIASES = {"Nm": "N m", "N.m": "N m", "N*m": "N m", "N·m": "N m", "kNm": "kN m", "kN.m": "kN m",
            "Nmm": "N mm", "N.mm": "N mm", "kg.m^2": "kg m^2", "kgm^2": "kg m^2", "kg m2": "kg m^2",
            "kgm2": "kg m^2", "kg·m^2": "kg m^2", "Nm/rad": "N m/rad", "N.m/rad": "N m/rad",
            "Nms/rad": "N m s/rad", "N.m.s/rad": "N m s/rad", "Ns/m": "N s/m", "N.s/m": "N s/m",
            "percent": "%", "µm": "um", "μm": "um", "µs": "us", "μs": "us", "sec": "s", "r/min": "rev/min",
            "RPM": "rpm", "rad/sec": "rad/s"}

DIMENSIONS: dict[str, str] = {
    "s": "a time", "rad": "an angle", "rad/s": "an angular speed", "Hz": "a frequency", "1/s": "a rate",
    "m": "a length", "m/s": "a speed", "m/s^2": "an acceleration", "N": "a force", "N m": "a torque",
    "kg": "a mass", "kg m^2": "a moment of inertia", "N/m": "a stiffness", "N m/rad": "a torsional stiffness",
    "N s/m": "a damping", "N m s/rad": "a torsional damping", "V": "a voltage", "1": "a ratio",
}

_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*\[([^\]]*)\]\s*$")


def _canonical(unit: str) -> str | None:
    text = " ".join(unit.strip().split())
    return text if text in UNITS else _ALIASES.get(text)


def to_si(values, unit: str, where: str) -> tuple[np.ndarray, str]:
    """``values`` written in ``unit`` converted to SI.

    Parameters
    ----------
    values : array_like
        Numbers in ``unit``.
    unit : str
        The unit as written (``"rpm"``, ``"kN"``, ``"%"``, ``"N m"``, ...; see :data:`UNITS`).
    where : str
        What the values are, for the error (``"run_up.csv: column motor_speed"``).

    Returns
    -------
    (ndarray, str)
        The values in SI and their SI unit (``"%"`` becomes a fraction, unit ``"1"``).
    """
    key = _canonical(unit)
    if key is None:
        known = ", ".join(UNITS)
        raise ConfigError(where, unit, f"a unit rigdyn converts: {known}") from None
    si, factor = UNITS[key]
    return np.asarray(values, dtype=float) * factor, si


def sha256(path: str | Path) -> str:
    """Hex SHA-256 of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def read_record(path: str | Path) -> xr.Dataset:
    """Read a CSV or NetCDF record into an ``xarray.Dataset`` in SI.

    Parameters
    ----------
    path : str or Path
        A ``.csv`` file (header ``name [unit],...``; ``#`` lines are comments) or a ``.nc`` file (variables
        with ``units``).

    Returns
    -------
    xarray.Dataset
        A time series (coordinate ``time`` [s], strictly increasing) or a table (dimension ``row``).
        Each variable has ``units`` (SI), ``source_unit`` (as written) and ``long_name``; the
        attributes hold ``source`` (the path), ``sha256`` and ``comments`` (the ``#`` lines).

    Raises
    ------
    ConfigError
        A file that cannot be read, a column without a unit or with an unknown one, a cell that is not a
        finite number, a repeated column, or a ``time`` that does not increase strictly.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(str(path), "no such file", "a CSV or NetCDF record that exists")
    suffix = path.suffix.lower()
    if suffix == ".csv" or suffix == ".txt":
        columns, units, comments = _read_csv(path)
    elif suffix in (".nc", ".nc4", ".netcdf", ".h5"):
        columns, units, comments = _read_netcdf(path)
    else:
        raise ConfigError(path.name, suffix or "no suffix", "a .csv or .nc file")
    return _dataset(path, columns, units, comments)


def _read_csv(path: Path) -> tuple[dict[str, np.ndarray], dict[str, str], list[str]]:
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as error:
        raise ConfigError(path.name, type(error).__name__, "a readable UTF-8 text file") from None
    comments, body = [], []
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if stripped.startswith("#"):
            comments.append(stripped[1:].strip())
        elif stripped:
            body.append((number, line))
    if not body:
        raise ConfigError(path.name, "no header", "a header line 'name [unit],...' and rows of numbers")
    header_line, header = body[0]
    fields = next(csv.reader([header]))
    names, units = [], {}
    for field in fields:
        match = _HEADER.match(field)
        if match is None:
            raise ConfigError(f"{path.name}: line {header_line}: column {field.strip()!r}", "no unit",
                              "a header cell 'name [unit]', e.g. 'time [s]' or 'tob [N m]'")
        name, unit = match.group(1), match.group(2).strip()
        if name in units:
            raise ConfigError(f"{path.name}: line {header_line}", f"column {name!r} twice", "each column once")
        if not unit:
            raise ConfigError(f"{path.name}: column {name}", "an empty unit []",
                              "the unit of the column ('[1]' for a pure number)")
        names.append(name)
        units[name] = unit
    rows = []
    for number, line in body[1:]:
        cells = next(csv.reader([line]))
        if len(cells) != len(names):
            raise ConfigError(f"{path.name}: line {number}", f"{len(cells)} cells", f"{len(names)}, one per column")
        row = []
        for name, cell in zip(names, cells):
            try:
                value = float(cell)
            except ValueError:
                value = math.nan if not cell.strip() else None
            if value is None or not math.isfinite(value):
                shown = cell.strip() or "an empty cell"
                raise ConfigError(f"{path.name}: line {number}: column {name}", shown, "a finite number")
            row.append(value)
        rows.append(row)
    if not rows:
        raise ConfigError(path.name, "a header and no rows", "at least one row of numbers")
    table = np.array(rows, dtype=float)
    return {name: table[:, i] for i, name in enumerate(names)}, units, comments


def _read_netcdf(path: Path) -> tuple[dict[str, np.ndarray], dict[str, str], list[str]]:
    try:
        ds = xr.load_dataset(path, engine="h5netcdf")
    except Exception as error:  # noqa: BLE001 - any failure to parse is a file the user must fix
        raise ConfigError(path.name, type(error).__name__, "a NetCDF-4 file h5netcdf can read") from None
    columns, units = {}, {}
    for name, var in {**ds.coords, **ds.data_vars}.items():
        if var.ndim != 1:
            raise ConfigError(f"{path.name}: variable {name}", f"{var.ndim} dimensions", "one dimension")
        if "units" not in var.attrs:
            raise ConfigError(f"{path.name}: variable {name}", "no units attribute", "a 'units' attribute")
        try:
            values = np.asarray(var.values, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(f"{path.name}: variable {name}", str(var.dtype), "numbers") from None
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise ConfigError(f"{path.name}: variable {name}: index {int(bad[0])}", float(values[bad[0]]),
                              "a finite number")
        columns[str(name)] = values
        units[str(name)] = str(var.attrs["units"])
    sizes = {v.size for v in columns.values()}
    if len(sizes) > 1:
        raise ConfigError(path.name, f"variables of lengths {sorted(sizes)}", "variables of one length")
    comments = [line for line in str(ds.attrs.get("comments", ds.attrs.get("history", ""))).splitlines() if line]
    return columns, units, comments


def _dataset(path: Path, columns: dict[str, np.ndarray], units: dict[str, str], comments: list[str]) -> xr.Dataset:
    data, coords = {}, {}
    dim = "time" if "time" in columns else "row"
    for name, values in columns.items():
        si_values, si = to_si(values, units[name], f"{path.name}: column {name} [unit]")
        attrs = {"units": si, "source_unit": units[name], "long_name": name.replace("_", " ")}
        if name == "time":
            if si != "s":
                raise ConfigError(f"{path.name}: column time", units[name], "a unit of time (s, ms, min)")
            step = np.diff(si_values)
            bad = np.flatnonzero(step <= 0)
            if bad.size:
                i = int(bad[0]) + 1
                what = "repeats" if step[bad[0]] == 0 else "goes back"
                raise ConfigError(f"{path.name}: column time: sample {i + 1}", f"{values[i]:g} {units[name]} ({what})",
                                  "times that increase strictly")
            coords["time"] = ("time", si_values, attrs | {"long_name": "time"})
        else:
            data[name] = (dim, si_values, attrs)
    if dim == "row":
        n = len(next(iter(columns.values())))
        coords["row"] = ("row", np.arange(1, n + 1), {"units": "1", "long_name": "row of the file"})
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(source=str(path), file=path.name, sha256=sha256(path), comments="\n".join(comments),
                    kind="time series" if dim == "time" else "table")
    return ds


def require(record: xr.Dataset, columns: Mapping[str, str | Sequence[str]], *, minimum: int = 1,
            time_series: bool | None = None) -> None:
    """Check that ``record`` has each column of ``columns`` in an SI unit of the right quantity.

    Parameters
    ----------
    record : xarray.Dataset
        As :func:`read_record` returns it.
    columns : mapping
        Column name -> the SI unit it must have (or a sequence of allowed SI units).
    minimum : int
        Fewest samples or rows the procedure needs.
    time_series : bool, optional
        True: the record must have a ``time`` coordinate; False: it must be a table.

    Raises
    ------
    ConfigError
        Naming the file and the first column that is missing or has a unit of another quantity.
    """
    name = record.attrs.get("file", "record")
    if time_series is True and "time" not in record.coords:
        raise ConfigError(f"{name}", "no time column", "a time series with a column 'time [s]'")
    if time_series is False and "row" not in record.dims:
        raise ConfigError(f"{name}", "a time series", "a table of rows (no time column)")
    present = [str(v) for v in record.data_vars]
    for column, allowed in columns.items():
        allowed = (allowed,) if isinstance(allowed, str) else tuple(allowed)
        if column not in record.variables:
            raise ConfigError(f"{name}: column {column}", "missing",
                              f"a column '{column} [unit]' ({_kind(allowed)}); the file has: "
                              f"{', '.join(present) or 'none'}")
        unit = record[column].attrs["units"]
        if unit not in allowed:
            raise ConfigError(f"{name}: column {column}", record[column].attrs.get("source_unit", unit),
                              f"a unit of {_kind(allowed)}")
    n = record.sizes.get("time", record.sizes.get("row", 0))
    if n < minimum:
        raise ConfigError(f"{name}", f"{n} samples" if "time" in record.dims else f"{n} rows",
                          f"at least {minimum} for this fit")


def _kind(allowed: tuple[str, ...]) -> str:
    examples = {si: [u for u, (s, _) in UNITS.items() if s == si][:4] for si in allowed}
    return " or ".join(f"{DIMENSIONS.get(si, si)} ({', '.join(examples[si])})" for si in allowed)


def cut_window(record: xr.Dataset, window_s, minimum: int) -> xr.Dataset:
    """``record`` cut to ``window_s`` = (start, end) [s] (None: all of it), with at least ``minimum`` samples.

    Raises
    ------
    ConfigError
        A window that is not START < END, that reaches outside the record, or that holds too few samples.
    """
    name = record.attrs.get("file", "record")
    t = record["time"].values
    if window_s is None:
        return record
    start, end = map(float, window_s)
    if not (math.isfinite(start) and math.isfinite(end) and start < end):
        raise ConfigError("--window", (start, end), "START < END [s]")
    if start < t[0] - 1e-9 * max(1.0, abs(t[0])) or end > t[-1] + 1e-9 * max(1.0, abs(t[-1])):
        raise ConfigError("--window", f"{start:g} to {end:g} s",
                          f"a window inside the record {name}, which runs from {t[0]:g} to {t[-1]:g} s")
    cut = record.sel(time=slice(start, end))
    if cut.sizes["time"] < minimum:
        raise ConfigError("--window", f"{start:g} to {end:g} s ({cut.sizes['time']} samples)",
                          f"a window of at least {minimum} samples of {name}")
    return cut
