"""A parameter map: a grid over two parameters, each grid point an ensemble, drawn as a map.

The map is one job whose members are (point, replica) pairs: member ``m`` is replica
``m % members_per_point`` of grid point ``m // members_per_point``, and point ``k`` sits at
``x[k % len(x)], y[k // len(x)]``. A map is therefore chunked, distributed and resumed like any other
job, and the per-member arrays come back on ``(y, x, replica)`` dimensions: the probability of
rotation of the pendulum is ``ds["rotating"].mean("replica")``.

The rig supplies ``run_members(point_config, values, member_indices, seed) -> {name: array}``, where
``values`` maps each axis name to one value per member (e.g. ``{"drive_amplitude": ...,
"drive_frequency": ...}``) and member keys come from the global member indices.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING

import numpy as np
import pydantic
import xarray as xr

from rigdyn.config import Config
from rigdyn.core.system import Variable
from rigdyn.errors import ConfigError
from rigdyn.execute.job import Job
from rigdyn.execute.runner import JobResult

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["Axis", "ParameterMapConfig", "map_dataset", "parameter_map_job", "plot_map"]

MemberFunction = Callable[[Config, dict[str, np.ndarray], np.ndarray, int], Mapping[str, np.ndarray]]
_RESERVED = {"member", "replica"}


class Axis(Config):
    """One axis of a map: a parameter's name, its values (in ``unit``) and what it is."""

    name: str = pydantic.Field(min_length=1, pattern=r"^\w+$")
    values: tuple[float, ...] = pydantic.Field(min_length=1)
    unit: str = "1"
    long_name: str = ""

    @classmethod
    def linspace(cls, name: str, start: float, stop: float, num: int, unit: str = "1",
                 long_name: str = "") -> "Axis":
        """``num`` evenly spaced values from ``start`` to ``stop`` (inclusive)."""
        return cls(name=name, values=tuple(np.linspace(start, stop, num).tolist()), unit=unit,
                   long_name=long_name)


class ParameterMapConfig(Config):
    """The job config of a map: the ensemble's fixed settings, the two axes, members per point."""

    point: pydantic.SerializeAsAny[Config]
    x: Axis
    y: Axis
    members_per_point: int = pydantic.Field(ge=1)

    @pydantic.model_validator(mode="after")
    def _distinct_axes(self) -> "ParameterMapConfig":
        if self.x.name == self.y.name or {self.x.name, self.y.name} & _RESERVED:
            raise ValueError(f"two axes with different names, neither of {sorted(_RESERVED)}")
        return self

    @property
    def members(self) -> int:
        return len(self.x.values) * len(self.y.values) * self.members_per_point


def parameter_map_job(name: str, point: Config, x: Axis, y: Axis, *, members_per_point: int, seed: int,
                      run_members: MemberFunction, variables: tuple[Variable, ...]) -> Job:
    """A job computing an ensemble of ``members_per_point`` members at every point of the x-y grid.

    Parameters
    ----------
    name : str
        The job's name (its store folder).
    point : Config
        Settings shared by every point (durations, steps, the other parameters).
    x, y : Axis
        The two mapped parameters.
    members_per_point : int
        Ensemble size at each point.
    seed : int
        Master seed; member keys come from (seed, global member index).
    run_members : callable
        ``run_members(point, values, member_indices, seed)``, module-level (workers import it).
    variables : tuple of Variable
        What ``run_members`` returns per member.

    Returns
    -------
    Job
    """
    clash = {v.name for v in variables} & {x.name, y.name, "replica"}
    if clash:
        raise ConfigError("variables", sorted(clash), f"variable names other than {x.name}, {y.name} and replica")
    config = ParameterMapConfig.from_dict({"point": point, "x": x, "y": y, "members_per_point": members_per_point})
    return Job(name, config, config.members, seed, functools.partial(_map_chunk, run_members), variables)


def _map_chunk(run_members: MemberFunction, config: ParameterMapConfig, members: np.ndarray,
               seed: int) -> Mapping[str, np.ndarray]:
    point = members // config.members_per_point
    nx = len(config.x.values)
    values = {config.x.name: np.asarray(config.x.values)[point % nx],
              config.y.name: np.asarray(config.y.values)[point // nx]}
    return run_members(config.point, values, members, seed)


def map_dataset(result: JobResult) -> xr.Dataset:
    """The members of a map job on ``(y, x, replica)`` dimensions, with the axes as coordinates."""
    config: ParameterMapConfig = result.job.config
    x, y, k = config.x, config.y, config.members_per_point
    data = {}
    for v in result.job.variables:
        a = result.arrays[v.name]
        a = a.reshape((len(y.values), len(x.values), k) + a.shape[1:])
        dims = (y.name, x.name, "replica") + tuple(f"{v.name}_axis{i}" for i in range(1, a.ndim - 2))
        data[v.name] = xr.Variable(dims, a, {"units": v.unit, "long_name": v.long_name or v.name})
    coords = {axis.name: (axis.name, np.asarray(axis.values), {"units": axis.unit,
                                                                "long_name": axis.long_name or axis.name})
              for axis in (x, y)}
    coords["replica"] = ("replica", np.arange(k), {"units": "1", "long_name": "ensemble member at a point"})
    return xr.Dataset(data, coords=coords, attrs=result.to_dataset().attrs)


def plot_map(values: xr.DataArray, *, title: str | None = None, figure: Figure | None = None) -> Figure:
    """Draw a 2-D DataArray (dims y, x) as a colour map, with the axes' names and units.

    Parameters
    ----------
    values : xarray.DataArray
        E.g. ``ds["rotating"].mean("replica")`` with ``long_name`` and ``units`` attributes.
    title : str, optional
    figure : matplotlib.figure.Figure, optional
        Drawn into (default: a new 5 x 4 in figure).
    """
    if values.ndim != 2:
        raise ValueError(f"plot_map draws 2-D data; got dims {values.dims} (reduce the others, e.g. .mean('replica'))")
    from matplotlib.figure import Figure  # drawing only: keep the import off the command's start

    figure = figure or Figure(figsize=(5, 4))
    ax = figure.add_subplot()
    y_name, x_name = values.dims

    def label(da: xr.DataArray) -> str:
        return f"{da.attrs.get('long_name', da.name)} [{da.attrs.get('units', '?')}]"

    mesh = ax.pcolormesh(values[x_name], values[y_name], values.values, shading="nearest")
    ax.set(xlabel=label(values[x_name]), ylabel=label(values[y_name]), title=title or "")
    figure.colorbar(mesh, ax=ax, label=label(values))
    return figure
