"""Shared by the rotor scenarios: the rig's physical parameters as a config block, and the Table 5.1 conditions.

Not a scenario itself (it registers nothing). :class:`RotorConfig` holds every value of thesis Table 5.2 in
SI with the unit in the field name, its defaults read from the packaged table; :class:`RotorScenarioConfig`
is the base of every rotor scenario's config (``[rotor]`` table, section phase, separation rule and an
optional Table 5.1 experiment whose added mass sets the imbalance). A TOML file changes what it names::

    scenario = "table5.3"
    [rotor]
    clearance_m = 6e-4
    imbalance_mass_kg = 0.03
"""

from __future__ import annotations

import functools
import math
from typing import Literal

import numpy as np
import pydantic

from rigdyn.config import Config, FieldError
from rigdyn.errors import ConfigError
from rigdyn.rotor.linear import grazing_frequency, max_radius
from rigdyn.rotor.model import RotorParams
from rigdyn.rotor.presets import table_5_1_experiments, table_5_2

__all__ = ["EXPERIMENTS", "RULES", "ExperimentName", "RotorConfig", "RotorScenarioConfig", "grazing_speed",
           "rig_differences"]

RULES = {"free": 0.0, "contact": 1.0}  # separation rule names -> RotorParams.separation_rule
_T52 = table_5_2()
EXPERIMENTS = table_5_1_experiments()
ExperimentName = Literal["5.3a", "5.3b", "5.4a", "5.4b", "5.5a", "5.5b", "5.6a", "5.6b", "5.7a", "5.7b", "5.8a",
                         "5.8b"]
assert set(ExperimentName.__args__) == set(EXPERIMENTS), "Table 5.1 and ExperimentName disagree"
Positive = pydantic.PositiveFloat
NonNegative = pydantic.NonNegativeFloat

# config field -> RotorParams field (Table 5.2 symbol)
FIELDS = {
    "rotor_mass_kg": "M",
    "rotor_stiffness_n_per_m": "k_r",
    "rotor_damping_x_ns_per_m": "c_rx",
    "rotor_damping_y_ns_per_m": "c_ry",
    "ring_stiffness_x_n_per_m": "k_sx",
    "ring_stiffness_y_n_per_m": "k_sy",
    "ring_damping_x_ns_per_m": "c_sx",
    "ring_damping_y_ns_per_m": "c_sy",
    "imbalance_mass_kg": "m",
    "imbalance_radius_m": "rho",
    "clearance_m": "gamma",
    "offset_x_m": "eps_x",
    "offset_y_m": "eps_y",
}


class RotorConfig(Config):
    """The rotor rig of Fig. 5.10 (SI); defaults: thesis Table 5.2 as packaged in ``rigdyn/data``.

    Attributes
    ----------
    rotor_mass_kg : float
        Rotor mass M [kg] (> 0).
    rotor_stiffness_n_per_m : float
        Rotor support stiffness k_r, both directions [N/m] (> 0).
    rotor_damping_x_ns_per_m, rotor_damping_y_ns_per_m : float
        Rotor viscous damping c_rx, c_ry [N s/m] (>= 0).
    ring_stiffness_x_n_per_m, ring_stiffness_y_n_per_m : float
        Snubber ring support stiffness k_sx, k_sy [N/m] (> 0).
    ring_damping_x_ns_per_m, ring_damping_y_ns_per_m : float
        Snubber ring support damping c_sx, c_sy [N s/m] (>= 0; > 0 for the separation rule "contact").
    imbalance_mass_kg, imbalance_radius_m : float
        Unbalance mass m [kg] and its distance from the rotor centre rho [m] (>= 0); m rho is the unbalance.
    clearance_m : float
        Radial clearance gamma between rotor and snubber ring [m] (> 0).
    offset_x_m, offset_y_m : float
        Static offset (eps_x, eps_y) of the rotor centre from the ring centre [m], inside the clearance.
    """

    rotor_mass_kg: Positive = _T52.M  # rotor mass M, Table 5.2
    rotor_stiffness_n_per_m: Positive = _T52.k_r  # rotor support stiffness k_r, both directions
    rotor_damping_x_ns_per_m: NonNegative = _T52.c_rx  # rotor viscous damping c_rx
    rotor_damping_y_ns_per_m: NonNegative = _T52.c_ry  # rotor viscous damping c_ry
    ring_stiffness_x_n_per_m: Positive = _T52.k_sx  # snubber ring support stiffness k_sx
    ring_stiffness_y_n_per_m: Positive = _T52.k_sy  # snubber ring support stiffness k_sy
    ring_damping_x_ns_per_m: NonNegative = _T52.c_sx  # snubber ring support damping c_sx
    ring_damping_y_ns_per_m: NonNegative = _T52.c_sy  # snubber ring support damping c_sy
    imbalance_mass_kg: NonNegative = _T52.m  # unbalance mass m
    imbalance_radius_m: NonNegative = _T52.rho  # distance rho of the unbalance mass from the rotor centre
    clearance_m: Positive = _T52.gamma  # radial clearance gamma between rotor and snubber ring
    offset_x_m: float = _T52.eps_x  # static offset eps_x of the rotor centre from the ring centre
    offset_y_m: float = _T52.eps_y  # static offset eps_y of the rotor centre from the ring centre

    @pydantic.model_validator(mode="after")
    def _offset_inside(self):
        # thesis 5.4: the rotor's static centre lies inside the clearance (else it rests on the ring)
        r, gamma = math.hypot(self.offset_x_m, self.offset_y_m), self.clearance_m
        # products, not powers: a huge offset gives inf here, where ** would raise OverflowError
        other_y = math.sqrt(max(gamma * gamma - self.offset_x_m * self.offset_x_m, 0.0))
        other_x = math.sqrt(max(gamma * gamma - self.offset_y_m * self.offset_y_m, 0.0))
        self.require(r < gamma, {
            "offset_x_m": f"an offset with |offset_x_m| < {other_x:.6g} [m] (offset length < clearance_m = {gamma} m)",
            "offset_y_m": f"an offset with |offset_y_m| < {other_y:.6g} [m] (offset length < clearance_m = {gamma} m)",
            "clearance_m": f"a clearance > the offset length {r:.6g} [m]"})
        return self

    def params(self, **changes: float) -> RotorParams:
        """The :class:`~rigdyn.rotor.model.RotorParams` of this rig, with ``omega``, ``phi0``... as given."""
        values = {symbol: float(getattr(self, name)) for name, symbol in FIELDS.items()}
        return RotorParams(**(values | changes))


class RotorScenarioConfig(Config):
    """Base of the rotor scenarios' configs: the rig, the section phase, the separation rule, an experiment.

    Attributes
    ----------
    rotor : RotorConfig
        The rig's parameters (Table 5.2 unless set).
    phi0 : float
        Unbalance phase at t = 0 [rad] (not given in the thesis).
    separation_rule : {"free", "contact"}
        After a separation the rotor is free until the gap closes ("free", default), or it stays in contact
        while separating would be inconsistent ("contact"; needs ring damping > 0 in both directions).
    experiment : str or None
        A Table 5.1 condition (the figure of its experimental bifurcation diagram, e.g. "5.8a"): its added
        mass becomes the imbalance mass at the Table 5.1 radius; ``"none"`` keeps ``rotor``'s imbalance.
        Exclusive with ``rotor.imbalance_mass_kg`` and ``rotor.imbalance_radius_m`` other than Table 5.2's.
    """

    rotor: RotorConfig = RotorConfig()  # the rig (Table 5.2 unless set)
    phi0: float = 0.0  # unbalance phase at t = 0, not given in the thesis [rad]
    separation_rule: Literal["free", "contact"] = "free"  # leaving the ring: "free" at once, "contact" while consistent
    experiment: ExperimentName | None = None  # Table 5.1 condition whose added mass is the imbalance mass

    @pydantic.model_validator(mode="after")
    def _rotor_rules(self):
        rotor = self.rotor
        given = rotor.model_fields_set
        if self.experiment is not None:
            # (a value equal to Table 5.2's is what a written-out config holds: the experiment replaces it)
            for name in ("imbalance_mass_kg", "imbalance_radius_m"):
                default = RotorConfig.model_fields[name].default
                if name in given and getattr(rotor, name) != default:
                    raise FieldError(("rotor", name), getattr(rotor, name),
                                     f'{default} (Table 5.2) or no value while experiment = {self.experiment!r} sets '
                                     'the imbalance (give one of the two, or experiment = "none")')
        if self.separation_rule == "contact":
            for name in ("ring_damping_x_ns_per_m", "ring_damping_y_ns_per_m"):
                value = getattr(rotor, name)
                if not value > 0:
                    if "separation_rule" in self.model_fields_set and name not in given:
                        raise FieldError("separation_rule", "contact",
                                         f"'free' while rotor.{name} = {value} (rule 'contact' compares the "
                                         "contact ring's velocity with the relaxing ring's: it needs damping > 0)")
                    raise FieldError(("rotor", name), value,
                                     "a damping > 0 [N s/m] with separation_rule = 'contact' (or the rule 'free')")
        return self

    def rig(self) -> RotorConfig:
        """The rig this config runs: ``rotor`` with the imbalance of ``experiment`` if one is named."""
        if self.experiment is None:
            return self.rotor
        row = EXPERIMENTS[self.experiment]
        return self.rotor.model_copy(update={"imbalance_mass_kg": row["added_mass_kg"],
                                             "imbalance_radius_m": row["radius_m"]})

    def rotor_params(self, **changes: float) -> RotorParams:
        """The RotorParams of a run: the rig, phi0 and the separation rule, then ``changes`` (``omega``)."""
        return self.rig().params(phi0=float(self.phi0), separation_rule=RULES[self.separation_rule], **changes)

    def is_table_5_2(self) -> bool:
        """Whether the rig is the thesis' Table 5.2 rig (whose numbers the thesis' model columns are of)."""
        return not rig_differences(self)


def rig_differences(config: RotorScenarioConfig) -> list[str]:
    """The rig's fields that differ from Table 5.2, as ``name = value [unit]`` texts (empty for the thesis rig)."""
    rig, default = config.rig(), RotorConfig()
    return [f"{name} = {getattr(rig, name):g}" for name in FIELDS if getattr(rig, name) != getattr(default, name)]


@functools.lru_cache(maxsize=256)
def grazing_speed(params: RotorParams) -> float | None:
    """The lowest spin speed [rad/s] at which the no-contact orbit touches the clearance, or None if none does.

    Table 5.2's bracket (50-94 rad/s) first, as :func:`rigdyn.rotor.linear.grazing_frequency`; for another
    rig, the first speed on a grid up to 4 natural frequencies where the orbit reaches the clearance brackets
    the root.
    """
    try:
        return grazing_frequency(params)
    except ConfigError:
        pass
    natural = math.sqrt(params.k_r / params.M)
    speeds = np.linspace(0.01 * natural, 4.0 * natural, 400)
    if not (np.all(np.isfinite(speeds)) and speeds[0] > 0):
        return None  # an extreme rig (a natural frequency of 0 or inf): no speed to search
    try:
        for lo, hi in zip(speeds, speeds[1:]):
            if max_radius(params.replace(omega=float(hi))) > params.gamma:
                if max_radius(params.replace(omega=float(lo))) > params.gamma:
                    return None  # touching at the lowest speed: the orbit starts on the ring
                return grazing_frequency(params, (float(lo), float(hi)))
    except (ConfigError, ValueError, ArithmeticError):
        return None  # non-finite orbits of an extreme rig
    return None
