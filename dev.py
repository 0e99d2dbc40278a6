"""Set up a virtual environment and run rigdyn's main job or its tests.

    python3 dev.py reproduce [ARGS...]   # rigdyn reproduce ARGS (default: every scenario)
    python3 dev.py test [PYTEST ARGS]    # the test suite (with `rigdyn reproduce --quick`), the benchmark smoke, the docs
    python3 dev.py docs                  # the documentation site, gallery run, into docs/_build/html
    python3 dev.py verdicts [--full] [ID ...]  # record a run's verdicts as the expected ones (a deliberate commit)

Only Python (>= 3.11) and pip are needed: the script creates `.venv` beside itself on first use
and installs rigdyn into it (editable, with the test extra, and the docs extra for `test` and `docs`).
"""

import os
import shutil
import subprocess
import sys
import time
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = ROOT / ".venv"
BIN = VENV / ("Scripts" if sys.platform == "win32" else "bin")
STAMP = VENV / ".rigdyn-installed"


def ensure_environment(extras: tuple[str, ...] = ("test",)) -> None:
    """Create the virtual environment and install rigdyn with ``extras``, once per change of pyproject.toml."""
    if not (BIN / "python").exists():
        venv.EnvBuilder(with_pip=True).create(VENV)
    recipe = (ROOT / "pyproject.toml").read_text()
    # the stamp: the extras installed, then the pyproject.toml they were installed from
    installed: set[str] = set()
    if STAMP.exists():
        first, _, stamped = STAMP.read_text().partition("\n")
        if first.startswith("extras:") and stamped == recipe:
            installed = set(first.removeprefix("extras:").split(","))
    if set(extras) <= installed:
        return
    extras = tuple(sorted(installed | set(extras)))
    print(f"dev.py: installing rigdyn and its dependencies into {VENV} (about 750 MB; 2-3 minutes on a "
          "fresh machine, pip's own lines follow)", flush=True)
    # pip's lines (one per package, "Installing collected packages", "Successfully installed") are the
    # progress of the longest step of a first run; --progress-bar off keeps CI logs free of bar redraws.
    pip = [str(BIN / "python"), "-m", "pip", "install", "--disable-pip-version-check", "--progress-bar", "off"]
    subprocess.run([*pip, "-e", f"{ROOT}[{','.join(extras)}]"], check=True)
    STAMP.write_text(f"extras:{','.join(extras)}\n{recipe}")


def run(*command: str) -> int:
    return subprocess.run([str(BIN / command[0]), *command[1:]], cwd=ROOT).returncode


def record_verdicts(*, full: bool, ids: list[str]) -> int:
    """Run the scenarios ``ids`` (all of them if none; quick sizes unless ``full``) and record their
    verdicts as the expected ones; the other scenarios' expectations stay."""
    out = ROOT / "rigdyn-out" / ("full" if full else "quick")
    if ids:
        out = out.with_name(out.name + "-some")
        shutil.rmtree(out, ignore_errors=True)  # the summary must hold these scenarios alone
    status = run("rigdyn", "reproduce", *ids, *([] if full else ["--quick"]), "--out", str(out))
    if status != 0:
        return status
    return run("python", "-m", "rigdyn.report.verdicts", str(out / "summary.json"))


def build_docs() -> int:
    """The Sphinx site into docs/_build/html: every page read again and every gallery example run.

    Warnings, broken internal references included, are errors (``-W -n``); ``--keep-going`` reports
    all of them. The generated API pages and gallery are written anew, so that a removed name or
    example leaves no page behind, and a fresh environment repeats every page's warnings.
    """
    docs = ROOT / "docs"
    for generated in ("api", "gallery"):
        shutil.rmtree(docs / generated, ignore_errors=True)
    begin = time.perf_counter()
    status = subprocess.run(
        [str(BIN / "python"), "-m", "sphinx", "-b", "html", "-E", "-W", "--keep-going", "-n", "-q",
         str(docs), str(docs / "_build" / "html")],
        cwd=ROOT, env={**os.environ, "MPLBACKEND": "Agg"}).returncode
    took = time.perf_counter() - begin
    if status == 0:
        print(f"dev.py: docs built in {took:.0f} s: {docs / '_build' / 'html' / 'index.html'}")
    else:
        print(f"dev.py: docs build failed after {took:.0f} s (warnings are errors; see above)", file=sys.stderr)
    return status


def main(argv: list[str]) -> int:
    if not argv or argv[0] not in ("reproduce", "test", "docs", "verdicts"):
        print("usage: python3 dev.py reproduce [ARGS...] | python3 dev.py test [PYTEST ARGS] | "
              "python3 dev.py docs | python3 dev.py verdicts [--full] [ID ...]", file=sys.stderr)
        return 2
    ensure_environment(("test", "docs") if argv[0] in ("test", "docs") else ("test",))
    if argv[0] == "reproduce":
        return run("rigdyn", "reproduce", *argv[1:])
    if argv[0] == "verdicts":
        return record_verdicts(full="--full" in argv[1:], ids=[a for a in argv[1:] if a != "--full"])
    if argv[0] == "docs":
        return build_docs()
    # The suite runs `rigdyn reproduce --quick` itself (tests/test_reproduce.py) and checks its verdicts.
    status = run("python", "-m", "pytest", "-q", *argv[1:])
    if status not in (0, 5):  # 5: pytest collected no test
        return status
    # the benchmark runner at tiny sizes: it must run and print its table (timings mean nothing here)
    status = run("python", str(ROOT / "benchmarks" / "run.py"), "--quick")
    if status != 0:
        return status
    # the documentation: a broken example, docstring or reference fails the build
    return build_docs()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
