"""Every model parameter of every registered scenario is reachable from its config, without editing code.

Each scenario's ``Config`` says which parameter sets its run builds: ``model_parameters()`` returns them by
name (the frozen ``Params`` dataclasses of the models, built from the config alone, with no simulation).
This test takes the scenario's default config, changes one config leaf at a time (each number, each item
of a list, each choice of a literal, a table that is off by default switched on and then each of its
leaves), rebuilds the parameter sets and records which of their fields moved. Every field of every set
must be moved by some config leaf, or be in :data:`EXEMPT` with the reason it is no physical parameter
of a rig (an index, a code the config chooses by name, a slot that only exists with more windows). The
exemptions are printed (``pytest -s``) and each must still be needed: one that no longer applies fails.

A scenario without ``model_parameters`` must be in :data:`NO_MODEL_PARAMETERS` with the reason.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from typing import Any

import numpy as np
import pydantic
import pytest

from rigdyn.config import Config
from rigdyn.errors import ConfigError
from rigdyn.scenarios import registry

# (Params class name, field) -> why no config field needs to move it
EXEMPT: dict[tuple[str, str], str] = {
    (kind, f"{edge}_{i}"): f"a switch-{edge} slot of window {i}: set by listing more windows (windows_s), where "
                           "the scenario has more than one"
    for kind in ("SlidingModeParams", "PISpeedParams", "SoftTorqueParams") for i in (2, 3, 4) for edge in ("on", "off")
} | {
    ("Actuator", "floor"): "the motor's floor acts in the controller's command (controller.floor, set by "
                           "actuator.floor_nm); the loop's own actuator clip stays open",
    ("Actuator", "ceiling"): "the motor's ceiling acts in the controller's command (controller.ceiling, set by "
                             "actuator.ceiling_nm); the loop's own actuator clip stays open",
    ("Actuator", "noise"): "the drill-string runs are deterministic, as the thesis': no actuator noise",
    ("PendulumParams", "gravity"): "standard gravity 9.81 m/s^2, not a property of the rig",
    ("RotationControlParams", "law"): "the law's code: chosen by the controller's name (controllers)",
    ("RotationControlParams", "switch_off"): "the switch-off's code: chosen by the controller's name (controllers)",
    ("RotationControlParams", "speed_rule"): "velocity comparison's speed rule: chosen by the controller's name "
                                             "(velocity_comparison or velocity_comparison_halves)",
    ("RotationControlParams", "v_ref_bottom"): "computed at run time from the period-1 orbit of the forcing",
    ("RotationControlParams", "v_ref_top"): "computed at run time from the period-1 orbit of the forcing",
    ("RotationControlParams", "orbit"): "computed at run time from the period-1 orbit of the forcing",
    ("RotationControlParams", "gain"): "0 for the uncontrolled pendulum ('none'), whatever the gains",
    ("RotationControlParams", "revolutions"): "read only by bang-bang's switch-off, which this run does not use",
    ("RotationControlParams", "orbit_tolerance"): "read only by the orbit-matched switch-off, which this run does "
                                                  "not use",
    ("RotationControlParams", "lag_rule"): "read only by time-delayed feedback, which this controller is not",
    ("RotationControlParams", "fixed_lag"): "read only by time-delayed feedback with a fixed lag",
    ("HarmonicForcing", "phase"): "the forcing phase at t = 0: drawn per trial from the seed (initiation), or 0 "
                                  "where the run starts on the period-1 orbit",
    ("HarmonicForcing", "hold"): "no frequency ramp in this study: the forcing frequency is constant",
    ("HarmonicForcing", "ramp_down"): "no frequency ramp in this study: the forcing frequency is constant",
    ("HarmonicForcing", "ramp_up"): "no frequency ramp in this study: the forcing frequency is constant",
}
# (scenario id, parameter-set name, field) -> why, for one scenario only
EXEMPT_IN: dict[tuple[str, str, str], str] = {}
for _id in ("fig4.8",):
    for _field in ("on_1", "off_1", "floor", "ceiling", "target_speed", "surface_gain", "c_hat", "ct_hat", "k_hat",
                   "jt_hat", "m_c", "m_ct", "m_k", "m_jt", "delta1", "delta2", "kappa"):
        EXEMPT_IN[_id, "controller", _field] = ("an open-loop run: the controller never switches on, only its "
                                                "open-loop torque (motor_torque_nm) acts")
for _name in ("open_loop",):
    for _field in ("on_1", "off_1", "target_speed", "surface_gain", "c_hat", "ct_hat", "k_hat", "jt_hat", "m_c",
                   "m_ct", "m_k", "m_jt", "delta1", "delta2", "kappa", "floor", "ceiling"):
        EXEMPT_IN["table4.3", _name, _field] = ("the uncontrolled run: the controller never switches on, only its "
                                                "open-loop torque (controller.open_loop_torque_nm) acts")

for _name in ("sliding_mode", "pi_speed", "soft_torque"):
    EXEMPT_IN["drill_control_comparison", _name, "off_1"] = ("the controllers stay on from switch_on_s to the end "
                                                             "of the run (the comparison's design)")
for _law in ("pi", "soft_torque", "sliding_mode"):
    for _field in ("on_1", "off_1"):
        EXEMPT_IN["map.drill_delay", _law, _field] = ("each charted loop acts from t = 0 to the end of every run "
                                                      "(the chart's runs start on steady drilling)")
for _case in "abcdef":
    EXEMPT_IN["table4.3", f"case_{_case}", "off_1"] = "each case stays on from switch_on_s to the end of the run"
    for _field in ("target_speed", "surface_gain", "ct_hat", "jt_hat", "m_ct", "m_jt"):
        EXEMPT_IN["table4.3", f"case_{_case}", _field] = (
            "a column of the Table 4.3 row the case names (the scenario reproduces the table); own settings run "
            "in fig4.11-fig4.21 with a [controller] table")

EXEMPT_IN["continuation.drill_stick_slip", "plant", "top_amplitude"] = (
    "0: the top speed is constant, so the stick-slip orbit is autonomous and can be continued in it")
for _field in ("top_frequency", "top_phase"):
    EXEMPT_IN["continuation.drill_stick_slip", "plant", _field] = (
        "of the top-speed perturbation, which is off (top_amplitude 0): it acts on nothing")

for _name in ("controller_none", "controller_tdf"):
    EXEMPT_IN["fig6.10", _name, "excitation_noise"] = (
        "the listed parameters are those of the first run, noise on the control (noise_on[0]); the run with "
        "noise_on = ['excitation'] puts the same half-width (noise_fraction) on the excitation")
for _case in "abcdef":
    EXEMPT_IN["fig6.23", f"wave_{_case}", "forcing_amplitude"] = (
        "the p of the Table 6.1 row (the scenario reproduces the table's cases); a case with a p of one's own "
        "goes into custom_cases")

# scenario id -> why it builds no model parameter set
NO_MODEL_PARAMETERS: dict[str, str] = {
    "fig3.18": "fits and plots the Table 3.3 laws from the thesis' tables; a user's own torque data goes through "
               "the fit commands, and a user's own law into the drill scenarios' [law] tables",
    "table4.1": "identifies the motor's torque map from the Table 4.1 pairs: the data are the input, no model runs",
    "table4.2": "identifies motor inertia and damping from run-up records (Table 4.2 or synthetic): the data are "
                "the input",
    "fig6.11": "sea-wave spectra: no rig model runs; significant heights and the gravity are config fields",
    "fig6.12": "realisations of a sea wave: no rig model runs; height, cut-off, components and amplitude rule are "
               "config fields",
    "fig6.13": "the spectrum's equal-energy components at full scale and scaled: no rig model runs; the wave's "
               "values and the pendulum length of the scaling are config fields",
    "fig6.15": "waves scaled to the rig: no rig model runs; the wave's values, the pendulum length and p are "
               "config fields",
}


# --- config leaves and their perturbations ------------------------------------------------------

def _unwrap(annotation: Any) -> tuple[Any, bool]:
    """(annotation without Annotated and None, whether None is allowed)."""
    optional = False
    while True:
        origin = typing.get_origin(annotation)
        if origin is typing.Annotated:
            annotation = typing.get_args(annotation)[0]
        elif origin in (typing.Union, types.UnionType):
            members = [a for a in typing.get_args(annotation) if a is not type(None)]
            optional = optional or len(members) < len(typing.get_args(annotation))
            if len(members) != 1:
                return annotation, optional
            annotation = members[0]
        else:
            return annotation, optional


def _is_config(annotation: Any) -> bool:
    return isinstance(annotation, type) and issubclass(annotation, Config)


def _filled(model: type[Config], check=None) -> dict[str, Any]:
    """A table for a config class that is off by default: the class's ``example()`` if it has one and the
    config takes it, else its required fields given plain values (the next candidate of a field the config
    refuses, until it validates)."""
    if hasattr(model, "example"):
        table = model.example().model_dump()
        try:
            (check or model.from_dict)(table)
            return table
        except ConfigError:
            pass
    options: dict[str, list[Any]] = {}
    for name, info in model.model_fields.items():
        if not info.is_required():
            continue
        annotation, _ = _unwrap(info.annotation)
        if typing.get_origin(annotation) is typing.Literal:
            options[name] = list(typing.get_args(annotation))
        elif annotation is int:
            options[name] = [2, 10, 1]
        elif annotation is str:
            options[name] = ["custom"]
        else:
            options[name] = [0.5, 0.1, 2.0, 50.0]
    chosen = {name: 0 for name in options}
    for _ in range(20):
        table = {name: options[name][i] for name, i in chosen.items()}
        try:
            (check or model.from_dict)(table)
            return table
        except ConfigError as error:
            name = error.field.split(".")[-1]
            if name not in chosen or chosen[name] + 1 >= len(options[name]):
                return table
            chosen[name] += 1
    return table


def _number_candidates(value: float | int | None, annotation: Any) -> list[Any]:
    if annotation is int or isinstance(value, int) and not isinstance(value, bool):
        base = 0 if value is None else int(value)
        return [base + 1, base - 1, base + 2]
    if value is None:
        return [0.5, 1.0, 100.0, 0.01, -0.5]
    v = float(value)
    if v == 0.0:
        return [0.01, -0.01, 0.1, 1.0]
    if math.isinf(v):
        return []
    return [v * 1.01, v * 0.99, v * 1.1, v * 0.9, v + 0.01, v - 0.01]


def _scalar_candidates(value: Any, annotation: Any) -> list[Any]:
    origin = typing.get_origin(annotation)
    if annotation is bool:
        return [not value]
    if origin is typing.Literal:
        return [v for v in typing.get_args(annotation) if v != value]
    if annotation in (int, float) or isinstance(value, (int, float)) and not isinstance(value, bool):
        return _number_candidates(value, annotation)
    if value is None and origin in (typing.Union, types.UnionType):
        literals = [a for a in typing.get_args(annotation) if typing.get_origin(a) is typing.Literal]
        if literals:
            return list(typing.get_args(literals[0]))
        return _number_candidates(None, float)
    return []


def _item_annotation(annotation: Any, index: int) -> Any:
    args = typing.get_args(annotation)
    if not args:
        return Any
    if args[-1] is Ellipsis or len(args) == 1:
        return args[0]
    return args[index] if index < len(args) else Any


def _sequence_variants(value: tuple, annotation: Any) -> list[tuple[str, list[tuple]]]:
    """For each scalar inside a (nested) tuple: its path label and the tuples with it changed."""
    out = []
    for i, item in enumerate(value):
        inner, _ = _unwrap(_item_annotation(annotation, i))
        if isinstance(item, (tuple, list)):
            for label, variants in _sequence_variants(tuple(item), inner):
                out.append((f"[{i}]{label}", [value[:i] + (v,) + value[i + 1:] for v in variants]))
        else:
            candidates = _scalar_candidates(item, inner if inner is not Any else type(item))
            out.append((f"[{i}]", [value[:i] + (c,) + value[i + 1:] for c in candidates]))
    return out


def _leaves(config: Config, prefix: tuple[str, ...] = (), reference: dict | None = None
            ) -> list[tuple[str, dict[str, Any], list[dict[str, Any]]]]:
    """Every leaf of ``config``: (dotted label, the reference table, partial tables that change the leaf).

    The reference is the table the changes are compared with: nothing (the default config), or for the
    leaves of a table that is off by default, that table switched on.
    """
    reference = reference or {}
    out = []
    for name, info in type(config).model_fields.items():
        value = getattr(config, name)
        annotation, optional = _unwrap(info.annotation)
        path = (*prefix, info.alias or name)
        label = ".".join(path)
        if isinstance(value, Config):
            out.extend(_leaves(value, path, reference))
        elif value is None and _is_config(annotation):
            # a table that is off by default (an explicit law): switch it on, then change each of its leaves
            root = type(_root(config))
            table = _filled(annotation, lambda t: root.from_dict(
                _completed(root, _merge(reference, _nest(path, t)))))
            switched = _completed(root, _merge(reference, _nest(path, table)))
            out.append((label, reference, [switched]))
            for sub, _, tables in _leaves(annotation.model_validate(table)):
                out.append((f"{label}.{sub}", switched, [_merge(switched, _nest(path, t)) for t in tables]))
        elif isinstance(value, tuple):
            for item_label, variants in _sequence_variants(value, annotation):
                out.append((label + item_label, reference, [_merge(reference, _nest(path, v)) for v in variants]))
        else:
            out.append((label, reference,
                        [_merge(reference, _nest(path, c)) for c in _scalar_candidates(value, info.annotation)]))
    return out


_ROOT: list[Config] = []


def _root(config: Config) -> Config:
    return _ROOT[-1] if _ROOT else config


def _completed(model: type[Config], table: dict[str, Any]) -> dict[str, Any]:
    """``table`` with the values a switched-on table needs beside it (an explicit law needs its weight on
    bit): a top-level field that the config names as missing, given 1.0, at most three times."""
    for _ in range(3):
        try:
            model.from_dict(table)
            return table
        except ConfigError as error:
            key = error.field.split(".")[0]
            if error.value is not None or key not in model.model_fields or key in table:
                return table
            table = table | {key: 1.0}
    return table


def _nest(path: tuple[str, ...], value: Any) -> dict[str, Any]:
    for key in reversed(path):
        value = {key: value}
    return value


def _merge(base: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in extra.items():
        out[key] = _merge(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


# --- what moved ---------------------------------------------------------------------------------

def _fields(params: Any) -> dict[str, Any]:
    return {f.name: getattr(params, f.name) for f in dataclasses.fields(params)}


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, (np.ndarray, list, tuple)) or isinstance(b, (np.ndarray, list, tuple)):
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=True))
    if dataclasses.is_dataclass(a) and dataclasses.is_dataclass(b):
        return all(_same(x, y) for x, y in zip(_fields(a).values(), _fields(b).values()))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def _build(scenario, data: dict[str, Any]):
    try:
        config = scenario.Config.from_dict(data)
        return config.model_parameters()
    except ConfigError:
        return None  # a perturbation the config refuses (out of range, breaks a rule): try the next one


def moved_fields(scenario) -> tuple[dict[str, dict[str, Any]], dict[tuple[str, str], list[str]]]:
    """The default parameter sets, and for each (set, field) the config leaves that move it."""
    base = scenario.Config().model_parameters()
    assert base and all(dataclasses.is_dataclass(p) for p in base.values()), scenario.id
    moved: dict[tuple[str, str], list[str]] = {}
    references: dict[str, Any] = {}
    _ROOT[:] = [scenario.Config()]
    for label, reference, tables in _leaves(scenario.Config()):
        key = repr(reference)
        if key not in references:
            references[key] = _build(scenario, reference) if reference else base
        before = references[key]
        if before is None:
            continue
        for table in tables:
            params = _build(scenario, table)
            if params is None:
                continue  # refused: try the leaf's next value
            for name, p in params.items():
                if name not in before or type(p) is not type(before[name]):
                    continue
                for field, value in _fields(p).items():
                    if not _same(value, _fields(before[name])[field]):
                        moved.setdefault((name, field), []).append(label)
            break
    return {name: _fields(p) for name, p in base.items()}, moved


SCENARIOS = registry.all_scenarios()


def test_every_scenario_says_which_parameters_it_builds():
    missing = [s.id for s in SCENARIOS if not hasattr(s.Config, "model_parameters")
               and s.id not in NO_MODEL_PARAMETERS]
    assert not missing, f"scenarios whose Config has no model_parameters() and no stated reason: {missing}"
    stale = [i for i in NO_MODEL_PARAMETERS if i in {s.id for s in SCENARIOS}
             and hasattr(registry.get(i).Config, "model_parameters")]
    assert not stale, f"NO_MODEL_PARAMETERS lists scenarios that now build parameters: {stale}"
    print("\nscenarios without model parameters:")
    for i, why in NO_MODEL_PARAMETERS.items():
        print(f"  {i}: {why}")


USED: set[tuple] = set()


@pytest.mark.parametrize("scenario", [s for s in SCENARIOS if hasattr(s.Config, "model_parameters")],
                         ids=lambda s: s.id)
def test_every_model_parameter_is_moved_by_a_config_field(scenario):
    base, moved = moved_fields(scenario)
    unreachable, exempted = [], []
    for name, fields in base.items():
        kind = type(scenario.Config().model_parameters()[name]).__name__
        for field in fields:
            if (name, field) in moved:
                continue
            why = EXEMPT_IN.get((scenario.id, name, field)) or EXEMPT.get((kind, field))
            if why is None:
                unreachable.append(f"{name}.{field} ({kind})")
            else:
                exempted.append(f"{name}.{field}: {why}")
                USED.add((scenario.id, name, field) if (scenario.id, name, field) in EXEMPT_IN else (kind, field))
    print(f"\n{scenario.id}: {sum(len(f) for f in base.values())} parameters, {len(exempted)} exempt")
    for line in exempted:
        print(f"  exempt {line}")
    assert not unreachable, (f"{scenario.id}: parameters no config field changes (reachable only by editing "
                             f"code): {', '.join(unreachable)}")
    # an exemption for a field that a config field moves is wrong: it would hide nothing but mislead
    wrongly = [f"{name}.{field}" for (name, field) in moved
               if (scenario.id, name, field) in EXEMPT_IN]
    assert not wrongly, f"{scenario.id}: exempt parameters that the config does move: {wrongly}"


def test_every_exemption_is_needed():
    # run after the parametrised test in this module (pytest keeps file order)
    if not USED:
        pytest.skip("runs after the per-scenario test in the same session")
    unused = [key for key in list(EXEMPT) + list(EXEMPT_IN) if key not in USED]
    assert not unused, f"exemptions no scenario needs any more: {unused}"


def test_the_walk_finds_a_parameter_that_only_code_sets():
    """The check can fail: a config whose parameter set has a field no config leaf reaches is caught."""

    @dataclasses.dataclass(frozen=True)
    class Toy:
        stiffness: float
        mass: float

    class ToyConfig(Config):
        stiffness_n_per_m: float = pydantic.Field(1.0, gt=0)

        def model_parameters(self):
            return {"toy": Toy(self.stiffness_n_per_m, 2.0)}  # the mass is fixed in code

    class ToyScenario:
        id = "toy"
        Config = ToyConfig

    base, moved = moved_fields(ToyScenario())
    assert ("toy", "stiffness") in moved and ("toy", "mass") not in moved
