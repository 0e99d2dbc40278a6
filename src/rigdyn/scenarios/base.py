"""The scenario protocol: one thesis figure or table as config, run, metrics and plot.

A scenario module defines an object with the attributes of :class:`Scenario` and registers it with
:func:`rigdyn.scenarios.registry.register`. ``run`` returns an :class:`xarray.Dataset` (units and long
names on every variable, :func:`provenance` in its attributes); ``metrics`` and ``plot`` read only
that Dataset, so a saved NetCDF file can be re-analysed and re-plotted without rerunning.
"""

from __future__ import annotations

import dataclasses
import datetime
import functools
import numbers
import subprocess
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

import rigdyn
from rigdyn.config import Config

if TYPE_CHECKING:
    import matplotlib.figure
    import xarray

__all__ = ["Quantity", "Scenario", "check_dataset", "provenance"]


@runtime_checkable
class Scenario(Protocol):
    """What every scenario provides.

    Attributes
    ----------
    id : str
        Short identifier, the thesis numbering (``"fig4.3"``, ``"tab5.1"``).
    title : str
        One line saying what the figure or table shows.
    Config : type[Config]
        The validated configuration; its defaults are the thesis setup.
    """

    id: str
    title: str
    Config: type[Config]

    def quick_config(self) -> Config:
        """Return a configuration with reduced sizes that runs in seconds (for CI)."""
        ...

    def run(self, config: Config, *, workers: int) -> xarray.Dataset:
        """Compute the scenario's data with up to ``workers`` threads or processes."""
        ...

    def metrics(self, ds: xarray.Dataset) -> dict[str, Quantity]:
        """Compare the Dataset's numbers with the thesis."""
        ...

    def plot(self, ds: xarray.Dataset) -> matplotlib.figure.Figure:
        """Draw the figure from the Dataset alone."""
        ...


@dataclasses.dataclass(frozen=True)
class Quantity:
    """A reproduced number next to the thesis value, or a checked claim.

    Parameters
    ----------
    thesis : float or None
        The value printed in the thesis; ``None`` when the thesis states only a range or a claim.
    reproduced : float
        The value rigdyn computes.
    unit : str
        Unit of ``thesis``, ``reproduced`` and ``tolerance`` (``"Hz"``, ``"rad/s"``, ``"1"``).
    tolerance : float or None
        Largest accepted ``abs(reproduced - thesis)``, in ``unit``.
    claim : str or None, optional
        The thesis statement, required when ``thesis`` is ``None``.
    ok : bool or None, optional
        Whether it holds. Computed as ``abs(reproduced - thesis) <= tolerance`` when both are given
        (passing a different value is an error); for a claim the scenario decides and passes it.
    """

    thesis: float | None
    reproduced: float
    unit: str
    tolerance: float | None
    claim: str | None = None
    ok: bool | None = None

    def __post_init__(self) -> None:
        # Frozen: normalise numpy scalars to Python types so that JSON and comparisons are plain.
        set_ = functools.partial(object.__setattr__, self)
        set_("reproduced", float(self.reproduced))
        if self.thesis is not None:
            set_("thesis", float(self.thesis))
        if self.tolerance is not None:
            set_("tolerance", float(self.tolerance))
            if not self.tolerance >= 0:
                raise ValueError(f"tolerance: got {self.tolerance!r}; allowed: a number >= 0")
        if self.thesis is None and not self.claim:
            raise ValueError("claim: got nothing; allowed: a statement (required when thesis is None)")
        if self.thesis is not None and self.tolerance is not None:
            computed = abs(self.reproduced - self.thesis) <= self.tolerance  # NaN compares False
            if self.ok is not None and bool(self.ok) != computed:
                raise ValueError(f"ok: got {self.ok!r}; allowed: {computed} (from thesis and tolerance)")
            set_("ok", bool(computed))
        elif self.ok is not None:
            set_("ok", bool(self.ok))
        elif self.thesis is None:
            raise ValueError("ok: got nothing; allowed: true or false (required for a claim)")


def provenance(config: Config, seed: int | None = None) -> dict[str, str | int]:
    """Attributes that record how a Dataset was made, to set on every Dataset a scenario returns.

    Parameters
    ----------
    config : Config
        The configuration the data was computed from.
    seed : int or None, optional
        The master seed of the random streams, if any.

    Returns
    -------
    dict[str, str | int]
        ``rigdyn_version``, ``config`` (JSON), ``config_type``, ``created`` (UTC, ISO 8601), and, when
        known, ``seed`` and ``git_sha``. Only strings and integers, so NetCDF can store them.
    """
    attrs: dict[str, str | int] = {
        "rigdyn_version": rigdyn.__version__,
        "config": config.model_dump_json(),
        "config_type": f"{type(config).__module__}.{type(config).__qualname__}",
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    if seed is not None:
        # NetCDF integers are 64-bit; a larger seed (e.g. 128-bit entropy) is kept exactly as text.
        attrs["seed"] = int(seed) if -(2**63) <= int(seed) < 2**63 else str(int(seed))
    sha = _git_sha()
    if sha is not None:
        attrs["git_sha"] = sha
    return attrs


@functools.cache
def _git_sha() -> str | None:
    """Return the commit of the rigdyn source tree, or ``None`` when it is not a git checkout.

    Returns
    -------
    str or None
        The full SHA of ``HEAD``, with ``"-dirty"`` appended when tracked files are modified.
    """
    package = Path(rigdyn.__file__).resolve().parent
    try:
        top, sha = _git(package, "rev-parse", "--show-toplevel", "HEAD").split()
        # An installed copy inside some other repository must not report that repository's commit.
        if (Path(top) / "src" / "rigdyn").resolve() != package:
            return None
        dirty = _git(package, "status", "--porcelain", "--untracked-files=no").strip()
    except (OSError, subprocess.SubprocessError, ValueError):
        return None
    return sha + ("-dirty" if dirty else "")


def _git(cwd: Path, *args: str) -> str:
    done = subprocess.run(
        ["git", *args], cwd=cwd, capture_output=True, text=True, timeout=10, check=True
    )
    return done.stdout


def check_dataset(ds: xarray.Dataset) -> None:
    """Check that a scenario's Dataset carries what principle 10 of the design asks for.

    Parameters
    ----------
    ds : xarray.Dataset
        The Dataset returned by a scenario's ``run``.

    Raises
    ------
    ValueError
        Naming the variables without ``units`` or ``long_name`` (dimensionless is ``"1"``), a missing
        provenance attribute, or an attribute NetCDF cannot store.
    """
    bare = [str(name) for name, v in ds.variables.items() if not {"units", "long_name"} <= set(v.attrs)]
    if bare:
        raise ValueError(f"variables without units or long_name attrs: {', '.join(bare)}")
    missing = [key for key in ("rigdyn_version", "config", "created") if key not in ds.attrs]
    if missing:
        raise ValueError(f"Dataset attrs lack {', '.join(missing)}: set attrs=provenance(config, seed)")
    owners = [("Dataset", ds.attrs)] + [(str(name), var.attrs) for name, var in ds.variables.items()]
    for owner, attrs in owners:
        for key, value in attrs.items():
            if not _netcdf_storable(value):
                raise ValueError(
                    f"{owner} attr {key!r} is a {type(value).__name__}, which NetCDF cannot store: "
                    "use a string (JSON for mappings), a number or an array"
                )


def _netcdf_storable(value: Any) -> bool:
    """Strings, non-boolean numbers and numeric or string arrays; NetCDF has no bool, None or dict."""
    if isinstance(value, (str, bytes)):
        return True
    if isinstance(value, (bool, np.bool_)):
        return False
    if isinstance(value, numbers.Number):
        return not isinstance(value, complex)
    if isinstance(value, (list, tuple)):
        strings = all(isinstance(v, str) for v in value)
        reals = all(isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_)) for v in value)
        return bool(value) and (strings or reals)
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "iufSU"
    return False

