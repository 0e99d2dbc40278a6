"""Example scenario: probability of rotation of the driven pendulum over drive amplitude and frequency.

Not a thesis figure and not registered: it shows how a scenario hands its ensemble to the executor
layer (``run(config, *, workers, execution=None)``), so that ``--cluster``, ``--scheduler``,
``--chunk-size`` and resuming into ``--out`` apply to it. Register it to use it from the command line::

    from rigdyn.scenarios.registry import register
    register(PendulumRotationMap)
"""

from __future__ import annotations

import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.config import Config, FieldError
from rigdyn.examples.driven_pendulum_jobs import PendulumEnsembleConfig, rotation_map_job
from rigdyn.execute import Axis, Execution, map_dataset, plot_map
from rigdyn.scenarios.base import Quantity, provenance

__all__ = ["PendulumRotationMap", "RotationMapConfig"]


class RotationMapConfig(Config):
    """A grid of drive amplitudes [rad/s^2] and frequencies [rad/s], an ensemble at each point."""

    point: PendulumEnsembleConfig = PendulumEnsembleConfig()  # the pendulum and the run at each point
    amplitude_rad_s2: tuple[float, float] = (0.0, 2.0)  # range of drive amplitudes of the map
    n_amplitude: int = pydantic.Field(21, ge=2)  # drive amplitudes of the map
    frequency_rad_s: tuple[pydantic.PositiveFloat, pydantic.PositiveFloat] = (0.4, 1.6)  # range of drive frequencies
    n_frequency: int = pydantic.Field(13, ge=2)  # drive frequencies of the map
    members_per_point: int = pydantic.Field(200, ge=1)  # ensemble members at each point
    seed: int = pydantic.Field(0, ge=0)  # seed of the members' initial states

    @pydantic.field_validator("amplitude_rad_s2", "frequency_rad_s")
    @classmethod
    def _a_range(cls, bounds: tuple[float, float], info: pydantic.ValidationInfo) -> tuple[float, float]:
        # the map's axis runs from the first value to the second; a drive amplitude is >= 0
        low = 0.0 if info.field_name == "amplitude_rad_s2" else None
        if not ((low is None or bounds[0] >= low) and bounds[0] < bounds[1]):
            raise FieldError((), bounds, "a range [low, high] with " + ("0 <= " if low is not None else "") +
                             "low < high")
        return bounds

    def model_parameters(self) -> dict:
        """The parameter set at the map's first point (lowest amplitude and frequency; the axes sweep the drive)."""
        from rigdyn.examples.driven_pendulum import DrivenPendulumParams

        p = self.point
        return {"pendulum": DrivenPendulumParams(p.damping_per_s, p.stiffness_per_s2, self.amplitude_rad_s2[0],
                                                 self.frequency_rad_s[0])}


class PendulumRotationMap:
    id = "example.rotation_map"
    title = "Example: probability of rotation of the driven pendulum over drive amplitude and frequency"
    Config = RotationMapConfig

    def quick_config(self) -> RotationMapConfig:
        return RotationMapConfig(point=PendulumEnsembleConfig(duration_s=40.0, window_s=10.0),
                                 n_amplitude=5, n_frequency=4, members_per_point=20)

    def run(self, config: RotationMapConfig, *, workers: int, execution: Execution | None = None) -> xr.Dataset:
        execution = execution or Execution.local(workers)
        amplitude = Axis.linspace("drive_amplitude", *config.amplitude_rad_s2, config.n_amplitude,
                                  "rad/s^2", "drive amplitude")
        frequency = Axis.linspace("drive_frequency", *config.frequency_rad_s, config.n_frequency,
                                  "rad/s", "drive frequency")
        job = rotation_map_job(config.point, amplitude, frequency, members_per_point=config.members_per_point,
                               seed=config.seed)
        ds = map_dataset(execution.run(job))
        probability = ds["rotating"].mean("replica")
        ds["rotation_probability"] = probability.assign_attrs(units="1", long_name="probability of rotation")
        return ds.assign_attrs(provenance(config, seed=config.seed))

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        undriven = float(ds["rotation_probability"].isel(drive_amplitude=0).max())
        return {"rotation_probability_without_drive": Quantity(
            None, undriven, "1", None, claim="a damped pendulum without drive does not keep rotating",
            ok=ds["drive_amplitude"].values[0] > 0 or undriven == 0.0)}

    def plot(self, ds: xr.Dataset) -> Figure:
        return plot_map(ds["rotation_probability"], title="driven pendulum: rotation")
