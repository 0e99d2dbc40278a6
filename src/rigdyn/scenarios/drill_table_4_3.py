"""Table 4.3: vibration reduction of the six experimental sliding-mode settings, in the model.

Each setting of Table 4.3 (cases a-f: w_d, lambda, c_t^, M_ct, J_t^, M_Jt; the other settings as in
section 4.4.2) runs on the 2-DOF model with the motor's 0.4 s delay and 22.62 N m floor, switched on
at 30 s on the developed stick-slip. Our vibration reduction is 1 - A_c / A_un with A the
peak-to-peak bit speed: A_un of the settled open-loop stick-slip (100-200 s of the Fig. 4.8 run),
A_c over the last 20 s of the controlled run. The thesis' values are experimental and its
definition is garbled ("VRF = A_c / A_un %" beside "reduction"), so the two are reported side by side
and marked as not comparable; the claim checked is only that each setting reduces the vibration.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.config import Config, TimeWindow, distinct
from rigdyn.core.system import Params
from rigdyn.drillstring import measures
from rigdyn.drillstring.control import SlidingModeParams
from rigdyn.drillstring.presets import table_4_3_settings
from rigdyn.scenarios.base import Quantity, provenance, setup_of
from rigdyn.scenarios.drill_common import (SAVE_STEP_S, ActuatorConfig, PlantConfig, SlidingModeConfig, simulate_loop,
                                           stack_runs)
from rigdyn.scenarios.registry import register

Positive = pydantic.PositiveFloat


class Table43Config(Config):
    """Table 4.3 in the model (SI)."""

    duration_s: Positive = 200.0  # simulated time from rest; cases a and b converge slowly: measure them settled
    switch_on_s: Positive = 30.0  # time at which the controller switches on
    measure_last_s: Positive = 20.0  # length of the run's end giving each case's amplitude A_c
    uncontrolled_window_s: TimeWindow = (100.0, 200.0)  # window of the open-loop run giving the amplitude A_un
    save_step_s: Positive = SAVE_STEP_S  # sampling step of the stored histories
    plant: PlantConfig = PlantConfig()
    actuator: ActuatorConfig = ActuatorConfig()
    # the settings Table 4.3 does not list (section 4.4.2), and the open-loop torque before switch-on; each
    # case replaces w_d, lambda, c_t^, M_ct, J_t^ and M_Jt with its row
    controller: SlidingModeConfig = SlidingModeConfig()
    cases: tuple[Literal["a", "b", "c", "d", "e", "f"], ...] = pydantic.Field(("a", "b", "c", "d", "e", "f"),
                                                                             min_length=1)  # Table 4.3 cases to run
    rtol: Positive = 1e-10  # relative tolerance of the integrator (absolute: rtol / 100) [1]

    @pydantic.field_validator("cases")
    @classmethod
    def _distinct(cls, cases: tuple[str, ...]) -> tuple[str, ...]:
        return distinct(cases, "a Table 4.3 case 'a'-'f'")  # each case is one run, named by its letter

    @pydantic.model_validator(mode="after")
    def _window_inside(self):
        end, duration = self.uncontrolled_window_s[1], self.duration_s
        self.require(end <= duration, {
            "uncontrolled_window_s": f"a window [start, end] [s] ending by duration_s = {duration} [s]",
            "duration_s": f"a duration >= the end of uncontrolled_window_s, {end} [s]"})
        self.require_order("save_step_s", "duration_s", unit="s")
        self.require(self.switch_on_s < duration, {
            "switch_on_s": f"a time < duration_s = {duration} [s]",
            "duration_s": f"a duration > switch_on_s = {self.switch_on_s} [s]"})
        self.require(self.measure_last_s < duration, {
            "measure_last_s": f"a duration < duration_s = {duration} [s]",
            "duration_s": f"a duration > measure_last_s = {self.measure_last_s} [s]"})
        return self

    def case_controller(self, case: str) -> SlidingModeConfig:
        """The sliding-mode settings of a Table 4.3 case: its row over ``controller``."""
        s = table_4_3_settings()[case]
        return self.controller.model_copy(update={
            "target_speed_rad_s": s["target_speed"], "surface_gain_per_s": s["surface_gain"],
            "ct_hat_nms_per_rad": s["ct_hat"], "m_ct": s["m_ct"], "jt_hat_kgm2": s["jt_hat"], "m_jt": s["m_jt"]})

    def open_loop(self) -> SlidingModeParams:
        """The controller of the uncontrolled run: never on, the open-loop torque only."""
        return SlidingModeParams(open_loop_torque=self.controller.open_loop_torque_nm)

    def model_parameters(self) -> dict[str, Params]:
        """The parameter sets of the runs: the plant, the actuator, the open-loop run's and each case's controller."""
        out: dict[str, Params] = {"plant": self.plant.params(), "actuator": self.actuator.params(),
                                  "open_loop": self.open_loop()}
        for case in self.cases:
            out[f"case_{case}"] = self.case_controller(case).params([(self.switch_on_s, None)], self.actuator)
        return out


@register
class Table43:
    id = "table4.3"
    title = "Table 4.3: vibration reduction 1 - A_c/A_un of the six sliding-mode settings (model vs experiment)"
    Config = Table43Config

    def quick_config(self) -> Table43Config:
        return Table43Config(duration_s=90.0, uncontrolled_window_s=(50.0, 90.0))

    def run(self, config: Table43Config, *, workers: int) -> xr.Dataset:
        plant = config.plant.params()
        settings = table_4_3_settings()
        runs = {"open loop": simulate_loop(plant, config.open_loop(), config.duration_s, save_step=config.save_step_s,
                                           rtol=config.rtol)}
        thesis = []
        for case in config.cases:
            thesis.append(settings[case]["vibration_reduction_percent"])
            smc = config.case_controller(case)
            runs[f"case {case}"] = simulate_loop(plant, smc.params([(config.switch_on_s, None)], config.actuator),
                                                 config.duration_s, delay=config.actuator.delay_s,
                                                 save_step=config.save_step_s, rtol=config.rtol)
        ds = stack_runs(runs)
        ds["thesis_reduction"] = ("case", thesis,
                                  {"units": "%", "long_name": "Table 4.3 (experimental, not comparable)"})
        ds = ds.assign_coords(case=("case", list(config.cases), {"units": "1", "long_name": "Table 4.3 case"}))
        ds.attrs.update(provenance(config))
        return ds

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        config = Table43Config.model_validate_json(ds.attrs["config"])
        t = ds["time"].values
        a_un = measures.peak_to_peak(t, ds["bit_speed"].sel(run="open loop").values, *config.uncontrolled_window_s)
        out = {}
        for case, thesis in zip(ds["case"].values, ds["thesis_reduction"].values):
            wb = ds["bit_speed"].sel(run=f"case {case}").values
            a_c = measures.peak_to_peak(t, wb, t[-1] - config.measure_last_s, t[-1])
            reduction = 100 * measures.reduction_from_amplitudes(a_un, a_c)
            out[f"vibration_reduction_case_{case}_percent"] = Quantity(
                float(thesis), reduction, "%", None, basis="not comparable",
                explanation="the thesis value is measured on the rig, whose string and bit the model does not "
                            "represent beyond Fig. 4.8's parameters, and its definition is garbled "
                            "(\"VRF = A_c / A_un %\" beside \"reduction\"); the model's 1 - A_c/A_un stands beside it")
            out[f"case_{case}_reduces_vibration"] = Quantity(
                None, reduction, "%", None, ok=bool(reduction > 0),
                claim="the setting reduces the peak-to-peak bit speed in the model (1 - A_c/A_un > 0)")
        return out

    def plot(self, ds: xr.Dataset) -> Figure:
        setup = setup_of(self, ds)
        config = setup.config
        metrics = self.metrics(ds)
        fig = Figure(figsize=(10, 3.9))
        left, right = fig.subplots(1, 2)
        cases = list(ds["case"].values)
        x = np.arange(len(cases))
        left.bar(x - 0.2, [metrics[f"vibration_reduction_case_{c}_percent"].reproduced for c in cases], 0.4,
                 label="model: 1 - A_c/A_un")
        if setup.thesis:
            left.bar(x + 0.2, ds["thesis_reduction"].values, 0.4, label="thesis (experimental)")
        left.set_xticks(x, cases)
        left.set(xlabel="sliding-mode setting (case) [1]", ylabel="vibration reduction [%]")
        left.legend(fontsize=7, frameon=False)
        t = ds["time"].values
        for run in ds["run"].values:
            right.plot(ds["twist"].sel(run=run).values[t >= t[-1] - config.measure_last_s],
                       ds["bit_speed"].sel(run=run).values[t >= t[-1] - config.measure_last_s], lw=0.6, label=run)
        right.set(xlabel=r"$\theta_t - \theta_b$ [rad]", ylabel=r"$\dot\theta_b$ [rad/s]")
        right.set_title(f"last {config.measure_last_s:g} s of each run" + setup.figure(" (cf. Fig. 4.22)"), fontsize=9)
        right.legend(fontsize=6, frameon=False)
        fig.suptitle(setup.title("Table 4.3", "vibration reduction 1 - A_c/A_un of the sliding-mode settings"),
                     fontsize=10)
        fig.tight_layout()
        return fig
