"""The ``rigdyn`` command: list, reproduce and run scenarios.

Every bad argument or configuration value ends the command with one line on stderr,
``rigdyn: error: <field>: got <value>; allowed: <what>``, and exit status 2, never a traceback.
A scenario that fails while running is not a bad argument: it is reported in summary.json, the other
scenarios still run, and the exit status is 1 at the end.
"""

from __future__ import annotations

import json
import os
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import click
import pydantic
from tqdm import tqdm

from rigdyn import __version__
from rigdyn.errors import ConfigError
from rigdyn.scenarios import registry

# The rest of rigdyn (numba, xarray, matplotlib: seconds to import) is imported by the commands that
# use it, so that `rigdyn list`, `rigdyn show` and `--help` answer at once.
if TYPE_CHECKING:
    from rigdyn.config import Config
    from rigdyn.execute import Execution
    from rigdyn.execute.ahead import RunAhead
    from rigdyn.scenarios.base import Scenario

__all__ = ["cli", "main"]

EXIT_FAILED = 1  # some scenario failed
EXIT_USAGE = 2  # a bad argument or configuration value (as click's own usage errors)
EXIT_VERDICTS = 3  # --strict: a verdict differs from the expected ones shipped with the package
EXIT_INTERRUPTED = 130  # the shell's convention for Ctrl-C

# click >= 8.2 raises this for a bare `rigdyn`; older versions print the help themselves.
_NO_ARGS_HELP = getattr(click.exceptions, "NoArgsIsHelpError", ())


class _Rigdyn(click.Group):
    """A click group whose errors are one line each (``rigdyn: error: ...``)."""

    def main(  # type: ignore[override]
        self,
        args: Sequence[str] | None = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        **extra: Any,
    ) -> int:
        """Run the command line; exit (``standalone_mode``) or return the exit status."""
        try:
            code = super().main(
                args, prog_name or "rigdyn", complete_var, standalone_mode=False, **extra
            )
            code = code if isinstance(code, int) else 0
        except _NO_ARGS_HELP as help_:
            click.echo(help_.ctx.get_help() if help_.ctx else "")
            code = 0
        except click.ClickException as error:
            code = _fail(error.format_message(), error.exit_code)
        except ConfigError as error:
            code = _fail(str(error), EXIT_USAGE)
        except pydantic.ValidationError as error:
            from rigdyn.config import config_error

            code = _fail(str(config_error(error)), EXIT_USAGE)
        except click.Abort:
            code = _fail("interrupted", EXIT_INTERRUPTED)
        except OSError as error:  # e.g. the disk filled up while writing summary.json
            code = _fail(str(error), EXIT_FAILED)
        if standalone_mode:
            sys.exit(code)
        return code


def _fail(message: str, code: int) -> int:
    click.echo(f"rigdyn: error: {' '.join(message.split())}", err=True)
    return code


class _Validated(click.ParamType):
    """A command line value validated by pydantic, so that its error reads like a config error."""

    def __init__(self, annotation: Any, name: str):
        self.annotation, self.name = annotation, name

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        from rigdyn.config import config_error

        adapter: pydantic.TypeAdapter[Any] = pydantic.TypeAdapter(self.annotation)
        # Command line text is read as JSON so that "0" is reported as the number 0.
        try:
            if isinstance(value, str):
                return adapter.validate_json(value)
            return adapter.validate_python(value)
        except pydantic.ValidationError as error:
            option = max(param.opts, key=len) if param is not None else self.name
            raise config_error(error, self.annotation, prefix=option) from None


def _cpu_count() -> int:
    """CPUs this process may use (the affinity mask, where the platform has one)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


_workers_option = click.option(
    "--workers",
    type=_Validated(Annotated[int, pydantic.Field(ge=1)], "N"),
    default=_cpu_count(),
    show_default="the number of usable CPUs",
    help="Threads or processes a scenario may use.",
)
_out_option = click.option(
    "--out",
    metavar="DIR",
    default="rigdyn-out",
    show_default=True,
    help="Folder for the .nc and .png files, summary.json and report.html.",
)


# --- scale-out (rigdyn.execute): where scenarios run their ensemble jobs -----------------------
_scheduler_option = click.option(
    "--scheduler",
    metavar="ADDRESS",
    default=None,
    help="Run ensemble jobs on this running dask.distributed scheduler (tcp://HOST:PORT).",
)
_cluster_option = click.option(
    "--cluster",
    metavar="local:N",
    default=None,
    help="Run ensemble jobs on a Dask cluster of N worker processes started on this machine.",
)
_chunk_size_option = click.option(
    "--chunk-size",
    type=_Validated(Annotated[int, pydantic.Field(ge=1)], "N"),
    default=None,
    show_default="chosen so that per-task overhead stays below 2%",
    help="Members per task of an ensemble job.",
)


def _execute_options(command: Callable[..., Any]) -> Callable[..., Any]:
    return _scheduler_option(_cluster_option(_chunk_size_option(command)))


def _progress_line(line: str) -> None:
    tqdm.write(line, file=sys.stderr)


# --- end of scale-out options -------------------------------------------------------------------


@click.group(cls=_Rigdyn, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "--version", prog_name="rigdyn", message="%(prog)s %(version)s")
def cli() -> None:
    """Reproduce the figures and tables of the thesis, or run your own scenario."""


@cli.command(name="list")
def list_() -> None:
    """List the scenarios: id and title."""
    scenarios = registry.listing()
    if not scenarios:
        click.echo("no scenarios are registered", err=True)
    width = max((len(id_) for id_, _ in scenarios), default=0)
    for id_, title in scenarios:
        click.echo(f"{id_:<{width}}  {title}")


@cli.command()
@click.argument("id_", metavar="ID")
@click.option("--quick", is_flag=True, help="The reduced sizes that `reproduce --quick` runs.")
def show(id_: str, quick: bool) -> None:
    """Print scenario ID's config as commented TOML: every field with its value, unit, what is
    allowed and what it means. Saved to a file, it runs unchanged with `rigdyn run`."""
    from rigdyn.config_toml import config_toml

    scenario = registry.get(id_)
    config = scenario.quick_config() if quick else scenario.Config()
    sizes = "the reduced sizes of --quick" if quick else "the thesis setup"
    click.echo(config_toml(config, scenario=scenario.id, title=f"{scenario.id}: {scenario.title} ({sizes})"),
               nl=False)


@cli.command()
@click.argument("ids", nargs=-1, metavar="[ID]...")
@click.option("--quick", is_flag=True, help="Reduced sizes that run in minutes (for CI).")
@click.option("--strict", is_flag=True,
              help="Exit with status 3 when a quantity's verdict differs from the expected one.")
@_out_option
@_workers_option
@_execute_options
def reproduce(
    ids: tuple[str, ...], quick: bool, strict: bool, out: str, workers: int,
    scheduler: str | None, cluster: str | None, chunk_size: int | None,
) -> int:
    """Run the thesis scenarios ID..., or all of them.

    Writes <out>/<id>.nc and <out>/<id>.png for each, and summary.json and report.html. With
    --strict, every verdict is compared with the expectations shipped with rigdyn
    (rigdyn/data/expected_verdicts.json) and each difference is printed.
    """
    from rigdyn.execute import ExecutorChoice, check_out_folder
    from rigdyn.report.verdicts import differences, expected_verdicts, verdicts

    # Every id is checked before anything runs: a typo must not cost the scenarios before it.
    scenarios = [registry.get(id_) for id_ in dict.fromkeys(ids)] if ids else registry.all_scenarios()
    jobs = [(s, s.quick_config if quick else s.Config) for s in scenarios]
    choice = ExecutorChoice(scheduler, cluster, workers)
    folder = _output_folder(out)
    check_out_folder(folder, jobs)  # before anything in the folder is touched
    with choice.open(out=folder, chunk_size=chunk_size, log=_progress_line) as execution:
        status = _run_scenarios(jobs, folder, workers, quick=quick, execution=execution)
    if strict:
        summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
        ran = {s.id for s, _ in jobs}
        changed = differences(expected_verdicts(quick), {k: v for k, v in verdicts(summary).items() if k in ran})
        for line in changed:
            click.echo(f"rigdyn: verdict changed: {line}", err=True)
        if changed and status == 0:
            status = EXIT_VERDICTS
    return status


@cli.command()
@click.argument("config_file", metavar="CONFIG.toml")
@_out_option
@_workers_option
@_execute_options
def run(
    config_file: str, out: str, workers: int,
    scheduler: str | None, cluster: str | None, chunk_size: int | None,
) -> int:
    """Run your own scenario from CONFIG.toml.

    The file names `scenario = "<id>"` and sets that scenario's config fields (tables for nested
    ones); it writes what `reproduce` writes.
    """
    from rigdyn.config import MISSING, load_toml
    from rigdyn.execute import ExecutorChoice, check_out_folder

    data = load_toml(config_file)
    id_ = data.pop("scenario", MISSING)
    if not isinstance(id_, str):
        known = ", ".join(s.id for s in registry.all_scenarios()) or "(none registered)"
        raise ConfigError("scenario", id_, f"a scenario id, one of {known}")
    scenario = registry.get(id_)
    config = scenario.Config.from_dict(data)
    for notice in config.notices():
        click.echo(f"rigdyn: warning: {notice}", err=True)
    jobs = [(scenario, lambda: config)]
    choice = ExecutorChoice(scheduler, cluster, workers)
    folder = _output_folder(out)
    check_out_folder(folder, jobs)  # before anything in the folder is touched
    with choice.open(out=folder, chunk_size=chunk_size, log=_progress_line) as execution:
        return _run_scenarios(jobs, folder, workers, quick=False, execution=execution)


def _output_folder(out: str) -> Path:
    path = Path(out)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ConfigError("--out", out, f"a folder that can be created ({error.strerror})") from None
    probe = path / f".rigdyn-write-test-{os.getpid()}"
    try:  # before any scenario runs: a folder that takes no files would lose every result
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as error:
        raise ConfigError("--out", out, f"a folder this user can write to ({error.strerror})") from None
    return path


def _run_scenarios(
    jobs: list[tuple[Scenario, Callable[[], Config]]], out: Path, workers: int, *, quick: bool,
    execution: Execution | None = None,
) -> int:
    """Run each scenario, rewriting summary.json and report.html after each; return the exit status.

    The entries of an earlier run of the same sizes in ``out`` stay in the summary and the report beside
    the ones run now, so that reproducing one scenario into a full output folder replaces that one alone.
    With a local executor, the scenarios run ahead in worker processes beside the command
    (:mod:`rigdyn.execute.ahead`), so that every core runs or compiles one, and they are taken, and
    their lines printed, as they are done.
    """
    import matplotlib

    matplotlib.use("agg")  # a batch job draws to files, never to a window
    entries = _earlier_entries(out, quick)
    ran: dict[str, dict[str, Any]] = {}
    for scenario, _ in jobs:  # a scenario run now is no longer reported from the earlier run
        entries.pop(scenario.id, None)
    _write_reports(entries, out, quick)
    with _run_ahead(jobs, out, workers, execution, quick) as ahead, \
            tqdm(ahead.in_turn(jobs), total=len(jobs), desc="scenarios", unit="scenario", file=sys.stderr,
                 disable=None) as bar:
        for scenario, configure in bar:
            bar.set_postfix_str(scenario.id)
            entries[scenario.id] = ran[scenario.id] = _run_one(scenario, configure, out, workers, execution, ahead)
            # the command's order, whichever scenario was done first
            entries = {**{k: v for k, v in entries.items() if k not in ran},
                       **{s.id: ran[s.id] for s, _ in jobs if s.id in ran}}
            _write_reports(entries, out, quick)
            tqdm.write(_result_line(scenario.id, ran[scenario.id], out), file=sys.stdout)
    for line in _closing_lines(ran, entries, out):
        tqdm.write(line, file=sys.stdout)
    failed = any(entry["status"] != "ok" for entry in ran.values())
    return EXIT_FAILED if failed else 0


def _closing_lines(ran: dict[str, dict[str, Any]], entries: dict[str, dict[str, Any]], out: Path) -> list[str]:
    """What a run ends with: counts per basis and outcome, the slowest scenarios, where the report is."""
    from rigdyn.report.summary import verdict_counts

    failed = [id_ for id_, entry in ran.items() if entry["status"] != "ok"]
    lines = [f"all {len(ran)} scenarios run" + (f", {len(failed)} failed ({', '.join(failed)})" if failed else "")
             + f": {_counts_line(verdict_counts(ran))}"]
    if len(ran) > 1:
        slowest = sorted(ran, key=lambda id_: -ran[id_]["seconds"])[:3]
        lines.append("slowest: " + ", ".join(f"{id_} {ran[id_]['seconds']:.1f} s" for id_ in slowest))
    report = out / "report.html"
    if len(entries) > len(ran):
        lines.append(f"report: {report} ({len(entries)} scenarios, {len(entries) - len(ran)} from an earlier run: "
                     f"{_counts_line(verdict_counts(entries))})")
    else:
        lines.append(f"report: {report}")
    return lines


def _run_ahead(
    jobs: list[tuple[Scenario, Callable[[], Config]]], out: Path, workers: int, execution: Execution | None,
    quick: bool,
) -> RunAhead:
    """The worker processes that run the scenarios ahead: none for a non-local executor."""
    from rigdyn.execute import LocalExecutor
    from rigdyn.execute.ahead import RunAhead

    ahead = []
    if execution is not None and isinstance(execution.executor, LocalExecutor):
        for scenario, configure in jobs:
            try:
                ahead.append((scenario, configure()))
            except Exception:  # noqa: BLE001 - reported when the scenario runs
                continue
    return RunAhead(ahead, workers=workers, out=out, quick=quick,
                    chunk_size=execution.chunk_size if execution else None)


def _earlier_entries(out: Path, quick: bool) -> dict[str, dict[str, Any]]:
    """The scenario entries of an earlier summary.json in ``out`` of the same sizes (none otherwise)."""
    try:
        summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
        if summary.get("quick") is not quick:
            return {}
        return {id_: entry for id_, entry in summary["scenarios"].items()
                if all("basis" in q for q in entry["quantities"].values())}  # not from an older rigdyn
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return {}


def _run_one(
    scenario: Scenario, configure: Callable[[], Config], out: Path, workers: int,
    execution: Execution | None = None, ahead: RunAhead | None = None,
) -> dict[str, Any]:
    """Run one scenario (or take its Dataset from ``ahead``) and write its files; any exception makes it a
    failed entry."""
    from rigdyn.execute import figure_png, run_scenario
    from rigdyn.report import scenario_entry
    from rigdyn.scenarios.base import Quantity, check_dataset, setup_changes

    files = {suffix: out / f"{scenario.id}{suffix}" for suffix in (".nc", ".png", ".traceback.txt")}
    for path in files.values():  # outputs of an earlier run must not pass for this one's
        path.unlink(missing_ok=True)
    done = ahead.take(scenario.id) if ahead is not None else None
    ran, png = (0.0, None) if done is None else done[1:]  # its run time and figure from a worker
    start = time.perf_counter()
    config = changed = None
    try:
        config = configure()
        changed = setup_changes(scenario, config)
        if done is None:
            ds = run_scenario(scenario, config, workers=workers, execution=execution)
        else:
            ds = done[0]
        check_dataset(ds)
        # Written before it is analysed, so that a failing metric or plot never costs the computed data.
        ds = ds.assign_attrs(scenario=scenario.id, title=scenario.title)
        ds.to_netcdf(files[".nc"], engine="h5netcdf")
        quantities = scenario.metrics(ds)
        wrong = [name for name, q in quantities.items() if not isinstance(q, Quantity)]
        if wrong:
            raise TypeError(f"metrics must be Quantity objects; not so for {', '.join(wrong)}")
        files[".png"].write_bytes(png if png is not None else figure_png(scenario, ds))
    except Exception as error:
        files[".traceback.txt"].write_text(traceback.format_exc(), encoding="utf-8")
        message = f"{type(error).__name__}: {error}"
        return scenario_entry(scenario.title, ran + time.perf_counter() - start, error=message, config=config,
                              changed=changed or ())
    entry = scenario_entry(scenario.title, ran + time.perf_counter() - start, quantities, config=config,
                           changed=changed)
    notices = config.notices()
    if notices:
        entry["warnings"] = notices
    return entry


def _write_reports(entries: dict[str, dict[str, Any]], out: Path, quick: bool) -> None:
    from rigdyn.report import build_summary, write_html, write_summary

    summary = build_summary(entries, quick=quick)
    write_summary(summary, out / "summary.json")
    write_html(summary, out)


def _result_line(id_: str, entry: dict[str, Any], out: Path) -> str:
    if entry["status"] != "ok":
        where = out / f"{id_}.traceback.txt"
        return f"{id_}: failed after {entry['seconds']:.1f} s: {entry['error']} (traceback in {where})"
    from rigdyn.report.summary import verdict_counts

    if entry.get("changed"):
        compared = {k: q for k, q in entry["quantities"].items() if q.get("of_config")}
        line = (f"{id_}: your configuration (changed {', '.join(entry['changed'])}): "
                f"{len(entry['quantities']) - len(compared)} quantities not compared with the thesis")
        if compared:
            line += f"; of the setup it selects: {_counts_line(verdict_counts({id_: {'quantities': compared}}))}"
        return f"{line} ({entry['seconds']:.1f} s)"
    return f"{id_}: {_counts_line(verdict_counts({id_: entry}))} ({entry['seconds']:.1f} s)"


def _counts_line(counts: dict[str, dict[str, int]]) -> str:
    """``predicted 3 of 4 hold, claim 5 of 5 hold, reported 2 not judged``: the bases present, in order."""
    parts = []
    for basis, tally in counts.items():
        judged = tally["held"] + tally["not held"]
        if judged:
            parts.append(f"{basis} {tally['held']} of {judged} hold")
        if tally["not judged"]:
            parts.append(f"{basis} {tally['not judged']} not judged")
    return ", ".join(parts) or "no quantities"


from rigdyn.cli_fit import fit  # noqa: E402 - the fit commands, registered below

cli.add_command(fit)


def main() -> None:
    """Entry point of the ``rigdyn`` console script."""
    cli.main(prog_name="rigdyn")
