"""The delayed loops at steady drilling: equilibrium, linearisations against simulation, the charts' claims."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rigdyn.analysis.delay_roots import rightmost_root
from rigdyn.drillstring.linear import loop_linearisation, steady_drilling
from rigdyn.errors import ConfigError
from rigdyn.scenarios import registry
from rigdyn.scenarios.drill_delay_chart import DelayChartConfig, run_points

CONFIG = DelayChartConfig(duration_s=70.0, window_s=(10.0, 70.0))


def _run(delay: float, gain: float, config: DelayChartConfig = CONFIG, law: str = "pi") -> dict[str, float]:
    out = run_points(config, {"delay": np.array([delay]), f"gain_{law}": np.array([gain])}, np.array([0]), 0)
    return {k: float(v[0]) for k, v in out.items()}


def test_steady_drilling_is_an_equilibrium_of_the_delayed_loop() -> None:
    still = _run(0.3, 20.0, CONFIG.model_copy(update={"perturbation_rad_s": 1e-12}))
    assert still["status"] == 0 and still["deviation_rms"] < 1e-9


@pytest.mark.parametrize(("law", "delay", "gain"), [("pi", 0.2, 20.0), ("pi", 0.4, 50.0), ("pi", 0.1, 5.0),
                                                     ("pi", 0.35, 10.0), ("soft_torque", 0.3, 20.0),
                                                     ("soft_torque", 0.1, 10.0)])
def test_the_simulated_growth_rate_is_the_rightmost_roots_real_part(law: str, delay: float, gain: float) -> None:
    # small deviations from steady drilling grow or decay as exp(Re(lambda) t): the nonlinear, event-accurate
    # simulation against the Chebyshev-collocated roots of the linearisation
    root = rightmost_root(loop_linearisation(CONFIG.plant.params(), CONFIG.controller(law, gain), delay))
    ran = _run(delay, gain, law=law)
    assert ran["growth_rate"] == pytest.approx(root.real, abs=0.1 * abs(root.real) + 2e-3)
    assert ran["stuck"] == 0.0


def test_velocity_weakening_without_control_is_unstable() -> None:
    # with k_p = k_i = 0 the bit sees the negative damping of the law through the string alone
    plant = CONFIG.plant.params()
    controller = DelayChartConfig(integral_gain_nm_per_rad=0.0).controller("pi", 1e-12)
    assert rightmost_root(loop_linearisation(plant, controller, 0.0)).real > 0


def test_the_quick_chart_holds_its_claims() -> None:
    scenario = registry.get("map.drill_delay")
    ds = scenario.run(scenario.quick_config(), workers=1)
    quantities = scenario.metrics(ds)
    for law in ("pi", "soft_torque"):
        assert quantities[f"{law}_decay_rate_matches_rightmost_root"].ok
        assert quantities[f"{law}_onset_within_one_step_of_boundary_rows"].ok
        assert np.isfinite(ds[f"critical_delay_{law}"].values).any()  # some row crosses the imaginary axis
    assert "root_real_sliding_mode" not in ds  # a switching law: simulated only


def test_bad_settings_name_the_field() -> None:
    with pytest.raises(ConfigError, match="floor_nm"):
        DelayChartConfig.from_dict({"floor_nm": 60.0})
    with pytest.raises(ConfigError, match="ceiling_factor"):
        DelayChartConfig.from_dict({"ceiling_factor": 0.5})
    with pytest.raises(ConfigError, match="laws"):
        DelayChartConfig.from_dict({"laws": ["pi", "pi"]})
    assert DelayChartConfig.from_dict({"sliding_mode": {"surface_gain_per_s": 2.0}}).notices() == [
        "sliding_mode.surface_gain_per_s: 2.0 has no effect: the chart sets it from surface_gains_per_s"]
    with pytest.raises(ConfigError, match="delays_s"):
        DelayChartConfig.from_dict({"delays_s": [0.5, 0.1, 0.1]})
    with pytest.raises(ConfigError, match="speed"):
        steady_drilling(CONFIG.plant.params(), 0.0)
    assert math.isfinite(steady_drilling(CONFIG.plant.params(), 3.1)[1])
