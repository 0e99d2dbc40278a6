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
import typing
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, Protocol, runtime_checkable

import numpy as np

import rigdyn
from rigdyn.config import Config

if TYPE_CHECKING:
    import matplotlib.figure
    import xarray

__all__ = ["BASES", "Basis", "Quantity", "Scenario", "Setup", "check_dataset", "git_sha", "provenance",
           "setup_changes", "setup_of"]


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


Basis = Literal["predicted", "calibrated", "derived", "not comparable", "claim", "reported"]
BASES: tuple[str, ...] = typing.get_args(Basis)
_COMPARED = ("predicted", "calibrated", "derived")  # a thesis number, a tolerance, ok computed
_UNJUDGED = ("not comparable", "reported")  # no verdict: ok is None


@dataclasses.dataclass(frozen=True)
class Quantity:
    """A reproduced number next to the thesis value, or a checked claim, with what kind of evidence it is.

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
        The statement checked (required for ``basis="claim"``); for other bases the thesis' words
        the number stands for, if any.
    ok : bool or None, optional
        Whether it holds. Computed as ``abs(reproduced - thesis) <= tolerance`` for the compared bases
        (passing a different value is an error); for a claim, the outcome of a predicate on the data
        that can fail; ``None`` (required) for ``"not comparable"`` and ``"reported"``.
    basis : str
        What the comparison is evidence of:

        - ``"predicted"``: an independent model output compared with a thesis number;
        - ``"calibrated"``: a model input was chosen to hit this number; the match is that input's
          provenance, not evidence (``explanation`` names the input). Without a thesis value: the
          inferred input itself, not judged;
        - ``"derived"``: arithmetic on the thesis' own tables;
        - ``"not comparable"``: model against an experiment the model does not represent;
        - ``"claim"``: a statement checked by a predicate that can fail on the data;
        - ``"reported"``: a number with no check.

        Required, except that a statement with a verdict and no thesis number (``thesis=None``,
        ``claim`` and ``ok`` given) is a ``"claim"``.
    tolerance_reason : str or None
        Why ``tolerance`` is what it is: the thesis' printed precision or the discretisation, never
        the result. Required with a tolerance.
    explanation : str or None
        Why the entry is not a plain held prediction: the calibrated input, why it is not comparable or
        not judged, or why it does not hold (a known thesis inconsistency, a reading, a model limit).
        Required for ``"calibrated"``, ``"not comparable"`` and ``"reported"``; a quantity that does not
        hold and has none is reported as ``"unexplained"``.
    of_config : bool
        True when ``thesis`` belongs to the setup the run's own config selects (a Table 5.1 experiment
        named in the config), so that the comparison stays when the config is a user's; False (default):
        the thesis number is of the scenario's default setup, and a run of another configuration reports
        the quantity without it.
    """

    thesis: float | None
    reproduced: float
    unit: str
    tolerance: float | None
    claim: str | None = None
    ok: bool | None = None
    basis: Basis = dataclasses.field(default=None, kw_only=True)  # type: ignore[assignment]
    tolerance_reason: str | None = dataclasses.field(default=None, kw_only=True)
    explanation: str | None = dataclasses.field(default=None, kw_only=True)
    of_config: bool = dataclasses.field(default=False, kw_only=True)

    def __post_init__(self) -> None:
        # Frozen: normalise numpy scalars to Python types so that JSON and comparisons are plain.
        set_ = functools.partial(object.__setattr__, self)
        if self.basis is None and self.thesis is None and self.claim and self.ok is not None:
            set_("basis", "claim")  # a statement with a verdict and no thesis number is a claim
        if self.basis not in BASES:
            raise ValueError(f"basis: got {self.basis!r}; allowed: one of {', '.join(BASES)}")
        set_("reproduced", float(self.reproduced))
        if self.thesis is not None:
            set_("thesis", float(self.thesis))
        if self.tolerance is not None:
            set_("tolerance", float(self.tolerance))
            if not self.tolerance >= 0:
                raise ValueError(f"tolerance: got {self.tolerance!r}; allowed: a number >= 0")
            if not self.tolerance_reason:
                raise ValueError("tolerance_reason: got nothing; allowed: why the tolerance is what it is")
        if self.basis == "calibrated" and self.thesis is None:
            if self.ok is not None or self.tolerance is not None:  # the inferred input itself
                raise ValueError(f"ok: got {self.ok!r}; allowed: None for a calibrated input without a thesis value")
        elif self.basis in _COMPARED:
            if self.thesis is None or self.tolerance is None:
                raise ValueError(f"thesis, tolerance: got {self.thesis!r}, {self.tolerance!r}; "
                                 f"allowed: numbers (required for basis {self.basis!r})")
            computed = abs(self.reproduced - self.thesis) <= self.tolerance  # NaN compares False
            if self.ok is not None and bool(self.ok) != computed:
                raise ValueError(f"ok: got {self.ok!r}; allowed: {computed} (from thesis and tolerance)")
            set_("ok", bool(computed))
        elif self.basis == "claim":
            if not self.claim:
                raise ValueError("claim: got nothing; allowed: the statement checked (required for a claim)")
            if self.ok is None:
                raise ValueError("ok: got nothing; allowed: true or false (required for a claim)")
            if self.tolerance is not None:
                raise ValueError(f"tolerance: got {self.tolerance!r}; allowed: None for a claim "
                                 "(state its threshold in the claim)")
            set_("ok", bool(self.ok))
        elif self.ok is not None:
            raise ValueError(f"ok: got {self.ok!r}; allowed: None (basis {self.basis!r} has no verdict)")
        if self.basis in ("calibrated", *_UNJUDGED) and not self.explanation:
            raise ValueError(f"explanation: got nothing; allowed: a reason (required for basis {self.basis!r})")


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
    sha = git_sha()
    if sha is not None:
        attrs["git_sha"] = sha
    return attrs


@dataclasses.dataclass(frozen=True)
class Setup:
    """The configuration a Dataset was made with, read back for a figure's titles and labels.

    Attributes
    ----------
    config : Config
        The configuration of ``ds.attrs["config"]``.
    changes : tuple[str, ...]
        Dotted names of the fields that differ from the nearer thesis setup (the scenario's defaults or
        its quick configuration); empty when the Dataset was made with one of them.
    """

    config: Any
    changes: tuple[str, ...]

    @property
    def thesis(self) -> bool:
        """Whether the Dataset was made with a thesis setup (the defaults or the quick configuration)."""
        return not self.changes

    def title(self, figure: str, what: str = "") -> str:
        """``"<figure> setup: <what>"`` for a thesis setup, ``"your configuration: <what>"`` otherwise.

        Parameters
        ----------
        figure : str
            The thesis figure the setup reproduces (``"Fig. 4.8"``).
        what : str, optional
            What the figure shows, with the numbers taken from the configuration or the Dataset.
        """
        head = f"{figure} setup" if self.thesis else "your configuration"
        return f"{head}: {what}" if what else head

    def figure(self, figure: str) -> str:
        """``figure`` for a thesis setup (a panel named after the thesis figure), else nothing."""
        return figure if self.thesis else ""


def setup_of(scenario: Scenario, ds: xarray.Dataset) -> Setup:
    """The configuration of a scenario's Dataset and the fields it changed from the thesis setup.

    Parameters
    ----------
    scenario : Scenario
        The scenario whose ``run`` made ``ds``.
    ds : xarray.Dataset
        Its Dataset, with the configuration as JSON in ``ds.attrs["config"]`` (:func:`provenance`).

    Returns
    -------
    Setup
        The configuration, and its changes from the defaults or from the quick configuration,
        whichever are fewer.
    """
    config = scenario.Config.model_validate_json(ds.attrs["config"])
    return Setup(config, setup_changes(scenario, config))


def setup_changes(scenario: Scenario, config: Config) -> tuple[str, ...]:
    """The fields in which ``config`` leaves the scenario's thesis setup: its changes from the defaults
    or from the quick configuration, whichever are fewer (none: a thesis setup)."""
    return tuple(min((config.changes_from(reference) for reference in (scenario.Config(), scenario.quick_config())),
                     key=len))


@functools.cache
def git_sha() -> str | None:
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

