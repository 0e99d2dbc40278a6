"""Set up a virtual environment and run rigdyn's main job or its tests.

    python3 dev.py reproduce [ARGS...]   # rigdyn reproduce ARGS (default: every scenario)
    python3 dev.py test [PYTEST ARGS]    # the test suite (with `rigdyn reproduce --quick`), the benchmark smoke
    python3 dev.py verdicts [--full]     # record a run's verdicts as the expected ones (a deliberate commit)

Only Python (>= 3.11) and pip are needed: the script creates `.venv` beside itself on first use
and installs rigdyn into it (editable, with the test extra).
"""

import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = ROOT / ".venv"
BIN = VENV / ("Scripts" if sys.platform == "win32" else "bin")
STAMP = VENV / ".rigdyn-installed"


def ensure_environment() -> None:
    """Create the virtual environment and install rigdyn, once per change of pyproject.toml."""
    if not (BIN / "python").exists():
        venv.EnvBuilder(with_pip=True).create(VENV)
    recipe = (ROOT / "pyproject.toml").read_text()
    if STAMP.exists() and STAMP.read_text() == recipe:
        return
    print(f"dev.py: installing rigdyn and its dependencies into {VENV} (about 750 MB; 2-3 minutes on a "
          "fresh machine, pip's own lines follow)", flush=True)
    # pip's lines (one per package, "Installing collected packages", "Successfully installed") are the
    # progress of the longest step of a first run; --progress-bar off keeps CI logs free of bar redraws.
    pip = [str(BIN / "python"), "-m", "pip", "install", "--disable-pip-version-check", "--progress-bar", "off"]
    subprocess.run([*pip, "-e", f"{ROOT}[test]"], check=True)
    STAMP.write_text(recipe)


def run(*command: str) -> int:
    return subprocess.run([str(BIN / command[0]), *command[1:]], cwd=ROOT).returncode


def record_verdicts(*, full: bool) -> int:
    """Run every scenario (quick sizes unless ``full``) and record its verdicts as the expected ones."""
    out = ROOT / "rigdyn-out" / ("full" if full else "quick")
    status = run("rigdyn", "reproduce", *([] if full else ["--quick"]), "--out", str(out))
    if status != 0:
        return status
    return run("python", "-m", "rigdyn.report.verdicts", str(out / "summary.json"))


def main(argv: list[str]) -> int:
    if not argv or argv[0] not in ("reproduce", "test", "verdicts"):
        print("usage: python3 dev.py reproduce [ARGS...] | python3 dev.py test [PYTEST ARGS] | "
              "python3 dev.py verdicts [--full]", file=sys.stderr)
        return 2
    ensure_environment()
    if argv[0] == "reproduce":
        return run("rigdyn", "reproduce", *argv[1:])
    if argv[0] == "verdicts":
        return record_verdicts(full="--full" in argv[1:])
    # The suite runs `rigdyn reproduce --quick` itself (tests/test_reproduce.py) and checks its verdicts.
    status = run("python", "-m", "pytest", "-q", *argv[1:])
    if status not in (0, 5):  # 5: pytest collected no test
        return status
    # the benchmark runner at tiny sizes: it must run and print its table (timings mean nothing here)
    return run("python", str(ROOT / "benchmarks" / "run.py"), "--quick")


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
