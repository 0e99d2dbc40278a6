"""Parameter maps: members laid out as (y, x, replica), chunked like any job, drawn as a map."""

import numpy as np
import pytest
from sample_jobs import DrawConfig, short_pendulum

from rigdyn.core.random import member_keys, uniforms
from rigdyn.core.system import Variable
from rigdyn.errors import ConfigError
from rigdyn.examples.driven_pendulum_jobs import rotation_map_job
from rigdyn.execute import Axis, LocalExecutor, map_dataset, parameter_map_job, plot_map, run_job


def echo_members(point, values, members, seed):
    """Returns the parameter values it was given, and a random draw per member."""
    return {"a_given": values["a"], "b_given": values["b"], "u": uniforms(member_keys(seed, members), 0)}


ECHO = (Variable("a_given", "m", "a"), Variable("b_given", "s", "b"), Variable("u", "1", "draw"))


def test_every_point_gets_its_own_parameter_values():
    x, y = Axis(name="a", values=(1.0, 2.0, 3.0), unit="m"), Axis(name="b", values=(10.0, 20.0), unit="s")
    job = parameter_map_job("test.map", DrawConfig(), x, y, members_per_point=4, seed=3,
                            run_members=echo_members, variables=ECHO)
    assert job.members == 24
    ds = map_dataset(run_job(job, executor=LocalExecutor(1), chunk_size=5))
    assert ds["a_given"].dims == ("b", "a", "replica")
    assert (ds["a_given"] == ds["a"]).all() and (ds["b_given"] == ds["b"]).all()
    assert ds["a"].attrs["units"] == "m" and ds["b"].attrs["units"] == "s"
    assert len(np.unique(ds["u"])) == 24  # every member its own stream
    figure = plot_map(ds["u"].mean("replica"), title="mean draw")
    assert figure.axes[0].get_xlabel() == "a [m]"


def test_bad_axes():
    with pytest.raises(ConfigError, match="two axes with different names"):
        parameter_map_job("m", DrawConfig(), Axis(name="a", values=(1.0,)), Axis(name="a", values=(1.0,)),
                          members_per_point=1, seed=0, run_members=echo_members, variables=ECHO)
    with pytest.raises(ConfigError, match="variable names"):
        parameter_map_job("m", DrawConfig(), Axis(name="a_given", values=(1.0,)), Axis(name="b", values=(1.0,)),
                          members_per_point=1, seed=0, run_members=echo_members, variables=ECHO)
    with pytest.raises(ConfigError, match="parameter: got 'drive_amp'"):
        rotation_map_job(short_pendulum(), Axis(name="drive_amp", values=(1.0,)),
                         Axis(name="damping", values=(0.1,)), members_per_point=1, seed=0)


def test_the_undriven_pendulum_never_keeps_rotating():
    amplitude = Axis.linspace("drive_amplitude", 0.0, 1.5, 3, "rad/s^2", "drive amplitude")
    frequency = Axis.linspace("drive_frequency", 0.5, 1.0, 2, "rad/s", "drive frequency")
    job = rotation_map_job(short_pendulum(40.0), amplitude, frequency, members_per_point=20, seed=1)
    probability = map_dataset(run_job(job, executor=LocalExecutor(2)))["rotating"].mean("replica")
    assert (probability.sel(drive_amplitude=0.0) == 0).all()
    assert probability.max() > 0
