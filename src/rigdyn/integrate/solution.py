"""Results of the integrators, and their conversion to xarray Datasets with units and provenance."""

from __future__ import annotations

import json
import dataclasses
from dataclasses import dataclass

import numpy as np
import xarray as xr

import rigdyn
from rigdyn.core.system import System
from rigdyn.errors import Status


def _provenance(system: System, seed: int | None) -> dict:
    return {
        "system": system.name,
        "parameters": json.dumps(system.params.as_dict()),
        "parameter_units": "SI",
        "modes": json.dumps(list(system.mode_names)),
        "seed": -1 if seed is None else int(seed),
        "rigdyn_version": rigdyn.__version__,
    }


def _state_variables(system: System, data: np.ndarray, dims: tuple[str, ...]) -> dict:
    return {
        s.name: xr.Variable(dims, data[..., i], {"units": s.unit, "long_name": s.long_name or s.name})
        for i, s in enumerate(system.states)
    }


@dataclass(frozen=True)
class Solution:
    """One trajectory from :func:`rigdyn.solve`.

    Attributes
    ----------
    t : array (n,)
        Output times [s].
    x : array (n, n_states)
        States at ``t`` (units of ``system.states``).
    mode : array (n,)
        Mode index at ``t``.
    event_t, event_guard, event_x_before, event_x_after, event_mode_after : arrays
        Every located crossing: time [s], guard index, the state before and after the reset, and the
        mode after it.
    z : array (n_discrete,)
        Discrete states at the end.
    status : Status
        How the run ended (``status.message`` says what to do if it is not ``SUCCESS``).
    n_steps, n_rejected, n_rhs : int
        Accepted steps, rejected steps and right-hand-side evaluations.
    """

    system: System
    t: np.ndarray
    x: np.ndarray
    mode: np.ndarray
    event_t: np.ndarray
    event_guard: np.ndarray
    event_x_before: np.ndarray
    event_x_after: np.ndarray
    event_mode_after: np.ndarray
    z: np.ndarray
    status: Status
    n_steps: int
    n_rejected: int
    n_rhs: int
    seed: int | None = None

    @property
    def ok(self) -> bool:
        return self.status.ok

    def __getitem__(self, name: str) -> np.ndarray:
        """A state's time series by name."""
        return self.x[:, self.system.state_names.index(name)]

    def to_xarray(self) -> xr.Dataset:
        """The trajectory and its events as a Dataset with units, long names and provenance."""
        names = [g.name for g in self.system.guards]
        ds = xr.Dataset(
            _state_variables(self.system, self.x, ("time",))
            | {"mode": xr.Variable(("time",), self.mode, {"long_name": "mode index", "units": "1"})},
            coords={"time": ("time", self.t, {"units": "s", "long_name": "time"})},
        )
        ds["event_time"] = xr.Variable(("event",), self.event_t, {"units": "s", "long_name": "event time"})
        ds["event_guard"] = xr.Variable(("event",), self.event_guard,
                                        {"units": "1", "long_name": "guard index: " + ", ".join(names)})
        ds.attrs |= _provenance(self.system, self.seed) | {"status": self.status.name,
                                                            "status_message": self.status.message}
        return ds


@dataclass(frozen=True)
class EnsembleResult:
    """Many members from :func:`rigdyn.simulate_ensemble`.

    Attributes
    ----------
    t : array (n_save,)
        Saved times [s] (none when only reducers were asked for).
    x : array (n_save, members, n_states)
        Saved states; NaN after a member stopped early.
    mode : array (n_save, members)
        Saved mode indices (-1 after a member stopped).
    x_final, z_final, mode_final : arrays
        Each member's state, discrete state and mode where it stopped.
    status : array (members,)
        :class:`Status` code per member.
    n_events : array (members,)
        Located crossings per member.
    t_final : float
        End of the time span [s].
    params : array (members or 1, n_params)
        Parameter rows used.
    summaries : dict of xarray.Variable
        The reducers' results by name, dims ("member", ...), with units and long names;
        ``summary_coords`` holds the coordinates of their other dims (frequency, guard, mode).
    """

    system: System
    t: np.ndarray
    x: np.ndarray
    mode: np.ndarray
    x_final: np.ndarray
    z_final: np.ndarray
    mode_final: np.ndarray
    status: np.ndarray
    n_events: np.ndarray
    seed: int
    t_final: float
    params: np.ndarray
    summaries: dict = dataclasses.field(default_factory=dict)
    summary_coords: dict = dataclasses.field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.x[..., self.system.state_names.index(name)]

    def to_xarray(self) -> xr.Dataset:
        """Saved states (time, member; left out when none were saved), final states, summaries and
        status per member, with provenance."""
        final = {f"{k}_final": v for k, v in _state_variables(self.system, self.x_final, ("member",)).items()}
        saved = self.t.size > 0  # no trajectory when only reducers were asked for
        trajectory = _state_variables(self.system, self.x, ("time", "member")) if saved else {}
        time = {"time": ("time", self.t, {"units": "s", "long_name": "time"})} if saved else {}
        ds = xr.Dataset(
            trajectory | final
            | self.summaries
            | {
                "status": xr.Variable(("member",), self.status,
                                      {"units": "1", "long_name": "status code: "
                                       + ", ".join(f"{s.value}={s.name}" for s in Status)}),
                "n_events": xr.Variable(("member",), self.n_events, {"units": "1", "long_name": "located events"}),
            },
            coords=time | {"member": ("member", np.arange(len(self.status)),
                                      {"units": "1", "long_name": "member index"})} | self.summary_coords,
        )
        ds.attrs |= _provenance(self.system, self.seed) | {"t_final": self.t_final}
        return ds
