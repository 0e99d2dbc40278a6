"""``rigdyn fit KIND FILE... [--out DIR]``: identify parameters from a user's measured files.

Each kind reads its files (``docs/fit.md``: CSV with ``name [unit]`` headers or NetCDF with ``units``),
fits, prints the estimates and writes ``<kind>.json``, ``.nc``, ``.png`` and ``.toml`` into ``--out``;
the ``.toml`` is the snippet ``rigdyn run`` takes, so ``rigdyn fit ... && rigdyn run DIR/<kind>.toml``
is the workflow. Exit status: 0 when every estimate is identified; 1 when the fit ran but some estimate
is on a bound, has a standard error above 100 % or has none (files written, marked, the snippet
commented out); 2 for bad input or a fit that gives no estimate (one line, nothing written).

The heavy imports (numpy, xarray, matplotlib, the fits) happen inside the commands, so that
``rigdyn list`` does not pay for them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import click

__all__ = ["fit"]

EXIT_NOT_IDENTIFIED = 1
EXIT_USAGE = 2

_out_option = click.option("--out", metavar="DIR", default="rigdyn-fit", show_default=True,
                           help="Folder for <kind>.json, .nc, .png and .toml.")
_window_option = click.option("--window", nargs=2, type=float, default=None, metavar="START END",
                              help="Fit only the record's times in [START, END] [s].")


class _FitFailed(click.ClickException):
    """A fit that gives no estimate: one line, exit status 2."""

    exit_code = EXIT_USAGE


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
def fit() -> None:
    """Identify parameters from your measured files: rigdyn fit KIND FILE... [--out DIR].

    Files are CSV (a header 'name [unit],...', '#' lines are comments) or NetCDF (variables with a
    'units' attribute); see docs/fit.md. Each kind writes <kind>.json, .nc, .png and .toml into --out;
    `rigdyn run DIR/<kind>.toml` runs the scenario with the fitted values. Exit status 1: some
    estimate is not identified (the files are marked so); 2: bad input.
    """


def _files(files: Sequence[str], kind: str, allowed: tuple[int, int | None]) -> None:
    low, high = allowed
    n = len(files)
    if n < low or (high is not None and n > high):
        count = f"{low}" if low == high else f"{low} to {high}" if high else f"at least {low}"
        raise click.UsageError(f"fit {kind}: got {n} files; allowed: {count}")


def _run(kind: str, files: Sequence[str], out: str, identify: Callable[[list[Any]], Any],
         command: str) -> int:
    """Read, fit, write and report; the exit status."""
    from pathlib import Path

    from rigdyn.errors import ConfigError
    from rigdyn.identify.fit import FitError
    from rigdyn.identify.output import write_identification
    from rigdyn.identify.records import read_record

    records = [read_record(f) for f in files]
    try:
        ident = identify(records)
    except FitError as error:
        raise _FitFailed(f"fit {kind}: {error}") from None
    folder = Path(out)
    try:
        paths = write_identification(ident, folder, files, command=command)
    except OSError as error:
        raise ConfigError("--out", out, f"a folder this user can write to ({error.strerror or error})") from None
    for name, value, error, unit in zip(ident.names, ident.values, ident.stderr, ident.units):
        relative = f" ({100 * abs(error / value):.2g} %)" if value and math.isfinite(error) else ""
        click.echo(f"{name} = {value:.6g} +- {error:.3g} [{unit}]{relative}")
    click.echo(f"wrote {', '.join(str(p) for p in paths.values())}")
    if ident.warnings:
        for line in ident.warnings:
            click.echo(f"rigdyn: warning: {line}", err=True)
        click.echo(f"rigdyn: fit {kind}: NOT IDENTIFIED ({len(ident.warnings)} warnings): the estimates above are "
                   f"not results; {paths['.toml']} is commented out", err=True)
        return EXIT_NOT_IDENTIFIED
    click.echo(f"run it: rigdyn run {paths['.toml']}" if "scenario" in ident.config else
               "no scenario takes these values")
    return 0


def _command(kind: str, files: Sequence[str], options: dict[str, Any]) -> str:
    given = " ".join(f"--{k.replace('_', '-')} {v}" for k, v in options.items() if v not in (None, False, ()))
    return " ".join(["rigdyn fit", kind, *files, given]).strip()


@fit.command(name="torque-law")
@click.argument("files", nargs=-1, metavar="FILE...")
@click.option("--law-speed-unit", type=click.Choice(["rpm", "rad/s"]), required=True,
              help="The reading of the fitted law: the speed unit lambda_d and lambda_str refer to (Table 3.3 "
                   "was fitted in rpm; chapter 4 reads it in rad/s). The files' speed unit is their header's.")
@click.option("--tob-sigma", type=float, default=None, metavar="N_M",
              help="TOB noise [N m]: absolute standard errors (default: scaled by the residual scatter).")
@click.option("--constant-friction", is_flag=True, help="Fit every level as constant friction (lambda_k only).")
@click.option("--levels", default=None, metavar="KN[,KN...]", help="Fit only these WOB levels [kN].")
@click.option("--wob-gap-kn", type=float, default=0.3, show_default=True,
              help="Sorted WOB values further apart than this start a new level [kN].")
@click.option("--use", type=int, default=1, show_default=True, help="The level whose law goes into the snippet.")
@_out_option
def torque_law(files: tuple[str, ...], law_speed_unit: str, tob_sigma: float | None, constant_friction: bool,
               levels: str | None, wob_gap_kn: float, use: int, out: str) -> int:
    """Eq. 3.1 per WOB level from tables of bit_speed, tob, wob (Tables 3.1-3.3)."""
    from rigdyn.drillstring.torque import identify_torque_law
    from rigdyn.errors import ConfigError

    _files(files, "torque-law", (1, None))
    wanted = None
    if levels is not None:
        try:
            wanted = [float(v) for v in levels.split(",") if v.strip()]
        except ValueError:
            raise ConfigError("--levels", levels, "WOB levels in kN separated by commas, e.g. 2.19,1.88") from None
    if not (math.isfinite(wob_gap_kn) and wob_gap_kn > 0):
        raise ConfigError("--wob-gap-kn", wob_gap_kn, "a WOB gap > 0 [kN]")
    options = dict(law_speed_unit=law_speed_unit, tob_sigma=tob_sigma, constant_friction=constant_friction,
                   levels=levels, wob_gap_kn=wob_gap_kn, use=use, out=out)
    return _run("torque-law", files, out, lambda records: identify_torque_law(
        records, law_speed_unit=law_speed_unit, tob_sigma=tob_sigma, constant_friction=constant_friction,
        levels_kn=wanted, wob_gap=1000.0 * wob_gap_kn, use=use), _command("torque-law", files, options))


@fit.command(name="motor")
@click.argument("files", nargs=-1, metavar="FILE")
@_window_option
@click.option("--linear-part", type=float, default=0.7, show_default=True,
              help="t_l of Eq. 4.14 [s]: the initial line of the two-point method.")
@click.option("--final-part", type=float, default=0.1, show_default=True,
              help="Fraction of the window at its end averaged as the final speed (Eq. 4.13).")
@click.option("--speed-sigma", type=float, default=None, metavar="RAD_S",
              help="Speed noise [rad/s]: absolute standard errors.")
@_out_option
def motor(files: tuple[str, ...], window: tuple[float, float] | None, linear_part: float, final_part: float,
          speed_sigma: float | None, out: str) -> int:
    """J_t, c_t from a run-up record (time, motor_speed, and motor_torque, torque_estimate or command)."""
    from rigdyn.drillstring.motor import identify_motor

    _files(files, "motor", (1, 1))
    options = dict(window=window, linear_part=linear_part, final_part=final_part, speed_sigma=speed_sigma)
    return _run("motor", files, out, lambda r: identify_motor(
        r[0], window_s=window, linear_part=linear_part, final_part=final_part, speed_sigma=speed_sigma),
        _command("motor", files, options))


@fit.command(name="motor-torque")
@click.argument("files", nargs=-1, metavar="FILE")
@click.option("--tob-sigma", type=float, default=None, metavar="N_M",
              help="TOB noise [N m]: absolute standard errors (needed for a pair of rows).")
@click.option("--speed-sigma", type=float, default=0.0, show_default=True, metavar="RAD_S",
              help="Steady-speed noise [rad/s] (with --tob-sigma).")
@click.option("--use", type=int, default=1, show_default=True,
              help="The requested torque whose T_t goes into the snippet.")
@_out_option
def motor_torque(files: tuple[str, ...], tob_sigma: float | None, speed_sigma: float, use: int, out: str) -> int:
    """Eq. 4.10: T_t and c_t per requested torque from steady runs (command, speed, tob)."""
    from rigdyn.drillstring.motor import identify_motor_torque

    _files(files, "motor-torque", (1, 1))
    options = dict(tob_sigma=tob_sigma, speed_sigma=speed_sigma, use=use)
    return _run("motor-torque", files, out, lambda r: identify_motor_torque(
        r[0], tob_sigma=tob_sigma, speed_sigma=speed_sigma, use=use), _command("motor-torque", files, options))


@fit.command(name="free-decay")
@click.argument("files", nargs=-1, metavar="FILE")
@click.option("--inertia", type=float, default=None, metavar="KG_M2",
              help="Moment of inertia of a torsional decay [kg m^2] (the BHA on the shaft, Fig. 3.15).")
@click.option("--mass", type=float, default=None, metavar="KG",
              help="Mass of a translational decay [kg] (the snubber ring, Fig. 5.13).")
@click.option("--inertia-stderr", type=float, default=0.0, show_default=True,
              help="Standard error of the inertia or mass, propagated into k and c.")
@click.option("--signal", default=None, help="The record's variable to fit (when it has several).")
@click.option("--scenario", type=click.Choice(["fig4.8", "fig4.3"]), default="fig4.8", show_default=True,
              help="The scenario of the snippet of a torsional decay.")
@_window_option
@_out_option
def free_decay(files: tuple[str, ...], inertia: float | None, mass: float | None, inertia_stderr: float,
               signal: str | None, scenario: str, window: tuple[float, float] | None, out: str) -> int:
    """Natural frequency, damping ratio, k and c from a free decay (displacement, angle or speed)."""
    from rigdyn.errors import ConfigError
    from rigdyn.identify.free_decay import identify_free_decay_record

    _files(files, "free-decay", (1, 1))
    for name, value in (("--inertia", inertia), ("--mass", mass)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise ConfigError(name, value, "a number > 0")
    if not (math.isfinite(inertia_stderr) and inertia_stderr >= 0):
        raise ConfigError("--inertia-stderr", inertia_stderr, "a number >= 0")
    options = dict(inertia=inertia, mass=mass, inertia_stderr=inertia_stderr, signal=signal, scenario=scenario,
                   window=window)
    return _run("free-decay", files, out, lambda r: identify_free_decay_record(
        r[0], inertia=inertia, mass=mass, inertia_stderr=inertia_stderr, signal=signal, window_s=window,
        scenario=scenario), _command("free-decay", files, options))


@fit.command(name="delay")
@click.argument("files", nargs=-1, metavar="FILE [FILE]")
@_window_option
@click.option("--max-dead-time", type=float, default=None, metavar="S",
              help="Upper bound of the dead time [s] (default: a quarter of the record).")
@click.option("--response-sigma", type=float, default=None,
              help="Response noise [SI unit of the response]: absolute standard errors.")
@click.option("--command", "command_name", default="command", show_default=True, help="The command's column.")
@click.option("--response", "response_name", default="response", show_default=True, help="The response's column.")
@_out_option
def delay(files: tuple[str, ...], window: tuple[float, float] | None, max_dead_time: float | None,
          response_sigma: float | None, command_name: str, response_name: str, out: str) -> int:
    """Actuator dead time and time constant (first order plus dead time) from command and response (Fig. 4.16)."""
    from rigdyn.identify.dead_time import identify_delay

    _files(files, "delay", (1, 2))
    options = dict(window=window, max_dead_time=max_dead_time, response_sigma=response_sigma)
    return _run("delay", files, out, lambda r: identify_delay(
        r, window_s=window, max_dead_time=max_dead_time, response_sigma=response_sigma, command=command_name,
        response=response_name), _command("delay", files, options))


@fit.command(name="trajectory")
@click.argument("files", nargs=-1, metavar="FILE")
@click.option("--scenario", default="fig4.8", show_default=True, help="The scenario whose model is fitted.")
@click.option("--param", "params", multiple=True, metavar="PATH",
              help="Dotted config field to fit (repeatable), e.g. plant.bha_inertia_kgm2.")
@click.option("--config", "config_file", default=None, metavar="BASE.toml",
              help="The scenario's other config fields (a TOML file as rigdyn run takes).")
@_window_option
@_out_option
def trajectory(files: tuple[str, ...], scenario: str, params: tuple[str, ...], config_file: str | None,
               window: tuple[float, float] | None, out: str) -> int:
    """Config fields of a scenario's model fitted to a measured time series."""
    from rigdyn.config import load_toml
    from rigdyn.errors import ConfigError

    _files(files, "trajectory", (1, 1))
    try:
        from rigdyn.identify.trajectory import fit_trajectory
    except ModuleNotFoundError as error:
        if error.name != "rigdyn.identify.trajectory":
            raise
        raise _FitFailed("fit trajectory: unavailable in this installation (no rigdyn.identify.trajectory)") from None
    base = None
    if config_file is not None:
        base = load_toml(config_file)
        named = base.pop("scenario", scenario)
        if named != scenario:
            raise ConfigError("--config", f"scenario = {named!r}", f"a config of --scenario {scenario}, or none named")
    parameters = params or ("plant.bha_inertia_kgm2",)
    options = dict(scenario=scenario, param=",".join(parameters), config=config_file, window=window)
    return _run("trajectory", files, out, lambda r: fit_trajectory(
        r[0], scenario=scenario, parameters=parameters, config=base, window_s=window),
        _command("trajectory", files, options))
