"""Generated kernel modules: written once per text and cached on disk, script and closure kernels too."""

import collections
import math
import os
import subprocess
import sys

import numba
import numpy as np
import pytest

from rigdyn.core import codegen
from rigdyn.errors import Status

SOURCE = """
@jit
def twice(x):
    return 2.0 * gain * draw(x)
"""


@numba.njit
def draw(x):
    return x


def test_importable_kernels_give_one_cached_file(tmp_path, monkeypatch):
    monkeypatch.setenv("RIGDYN_KERNEL_DIR", str(tmp_path))
    first = codegen.compile_module("probe", SOURCE, {"draw": draw}, {"gain": 1.5})
    again = codegen.compile_module("probe", SOURCE, {"draw": draw}, {"gain": 1.5})
    files = list((tmp_path / codegen.PACKAGE).glob("probe_*.py"))
    assert len(files) == 1 and first is again
    assert first.twice(2.0) == 6.0
    other = codegen.compile_module("probe", SOURCE, {"draw": draw}, {"gain": 2.5})
    assert other is not first and len(list((tmp_path / codegen.PACKAGE).glob("probe_*.py"))) == 2
    assert "gain = 1.5" in files[0].read_text()


def test_kernel_code_enters_the_file_name():
    @numba.njit
    def a(x):
        return x + 1.0

    @numba.njit
    def b(x):
        return x + 2.0

    assert codegen._fingerprint(a) != codegen._fingerprint(b)


def offset_kernel(offset):
    @numba.njit
    def shifted(x):
        return draw(x) + offset

    return shifted


def test_closures_are_written_out_with_their_values(tmp_path, monkeypatch):
    """A closure's module holds its source and its variables' values: another value, another file."""
    monkeypatch.setenv("RIGDYN_KERNEL_DIR", str(tmp_path))
    module = codegen.compile_module("probe", SOURCE, {"draw": offset_kernel(1.0)}, {"gain": 1.0})
    assert module.twice(1.0) == 4.0
    again = codegen.compile_module("probe", SOURCE, {"draw": offset_kernel(1.0)}, {"gain": 1.0})
    other = codegen.compile_module("probe", SOURCE, {"draw": offset_kernel(2.5)}, {"gain": 1.0})
    assert again is module and other is not module and other.twice(1.0) == 7.0
    written = sorted((tmp_path / codegen.PACKAGE).glob("kernel_shifted_*.py"))
    assert len(written) == 2
    assert {"offset = 1.0" in f.read_text() for f in written} == {True, False}
    assert all(" import draw" in f.read_text() for f in written)  # an importable callee is imported


def test_kernels_reading_objects_compile_in_memory(tmp_path, monkeypatch):
    """A value that is no literal (here a namedtuple) keeps the kernel in memory, with a warning."""
    monkeypatch.setenv("RIGDYN_KERNEL_DIR", str(tmp_path))
    point = collections.namedtuple("Point", "a")(3.0)

    @numba.njit
    def local(x):
        return point.a * x

    with pytest.warns(UserWarning, match="closure variable 'point' is a value of type Point"):
        module = codegen.compile_module("probe", SOURCE, {"draw": local}, {"gain": np.float64(1.0)})
    assert module.twice(1.0) == 6.0
    assert not (tmp_path / codegen.PACKAGE).exists()


def test_literals_give_back_their_values():
    values = [np.array([[1.0, np.nan], [-0.0, np.inf]]), np.asfortranarray(np.arange(6.0).reshape(2, 3)),
              np.array([True, False]), np.float32(0.1), np.int32(-3), math.inf, -math.inf, (1, 2.5), (1,),
              complex(1.0, math.nan), None, "text"]
    for value in values:
        back = eval(codegen._literal(value), {"np": np, "math": math})
        assert type(back) is type(value) and repr(back) == repr(value)
        if isinstance(value, np.ndarray):
            assert back.tobytes() == value.tobytes() and back.flags.c_contiguous == value.flags.c_contiguous
    for value in (collections.namedtuple("P", "a")(1.0), Status.SUCCESS, [1.0], object()):
        with pytest.raises(codegen.Unwritable):
            codegen._literal(value)


# A script's kernels: a global constant, a module-level helper and a closure, all in __main__.
SCRIPT = """
import numba
import numpy as np
from numba.core import event
from rigdyn.core import codegen

GAIN = {gain}


@numba.njit
def double(x):
    return 2.0 * x


def scaled(offset):
    @numba.njit(fastmath={{"nnan", "ninf"}})
    def kernel(x):
        return GAIN * double(x) + offset + np.sqrt(4.0)

    return kernel


source = "@jit\\ndef twice(x):\\n    return 2.0 * gain * draw(x)\\n"
with event.install_recorder("numba:compile") as compiles:
    module = codegen.compile_module("probe", source, {{"draw": scaled({offset})}}, {{"gain": 1.0}})
    value = module.twice(1.0)
print(value, sum(1 for _, e in compiles.buffer if e.is_start))
"""


def run_script(path, env, gain=3.0, offset=0.5):
    path.write_text(SCRIPT.format(gain=gain, offset=offset))
    done = subprocess.run([sys.executable, str(path)], env=env, capture_output=True, text=True, check=True)
    value, compiles = done.stdout.split()
    return float(value), int(compiles)


def test_script_kernels_are_cached_on_disk(tmp_path):
    """Kernels defined in a script compile in its first run only; an edited constant compiles again."""
    env = dict(os.environ, RIGDYN_KERNEL_DIR=str(tmp_path / "kernels"), NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    script = tmp_path / "example.py"
    first = run_script(script, env)
    assert first[0] == 2.0 * (3.0 * 2.0 + 0.5 + 2.0) and first[1] > 0
    assert run_script(script, env) == (first[0], 0)  # a new process: loaded from numba's cache
    folder = tmp_path / "kernels" / codegen.PACKAGE
    assert len(list(folder.glob("kernel_kernel_*.py"))) == 1 and len(list(folder.glob("probe_*.py"))) == 1
    edited = run_script(script, env, gain=4.0)
    assert edited[0] == 2.0 * (4.0 * 2.0 + 0.5 + 2.0) and edited[1] > 0
    assert len(list(folder.glob("kernel_kernel_*.py"))) == 2
    assert run_script(script, env, gain=4.0, offset=1.5)[1] > 0  # a closure's value, too
    assert len(list(folder.glob("kernel_kernel_*.py"))) == 3


def test_numba_options_enter_the_fingerprint():
    """The same source compiled with another option (inline, fastmath) is other machine code."""
    def body(x):
        return 2.0 * x

    plain, inlined = numba.njit(body), numba.njit(inline="always")(body)
    assert codegen._fingerprint(plain) != codegen._fingerprint(inlined)
    assert codegen._fingerprint(plain) == codegen._fingerprint(numba.njit(body))


def test_fingerprints_are_the_same_in_every_process():
    """No addresses of nested code (a comprehension), no set order (fastmath flags) in a file's name."""
    @numba.njit(fastmath={"nsz", "arcp", "nnan"})
    def listing(x):
        return sum([v for v in x])

    text = codegen._fingerprint(listing)
    assert " at 0x" not in text and "{'arcp', 'nnan', 'nsz'}" in text


SOLVE_ONCE = """
from numba.core import event
compiles = event.RecordingListener()
event.register("numba:compile", compiles)
from rigdyn.examples.driven_pendulum import driven_pendulum
from rigdyn.integrate.solve import solve
solve(driven_pendulum(), [0.1, 0.0], (0.0, 1.0))
print(sum(1 for _, e in compiles.buffer
          if e.is_start and getattr(e.data.get("dispatcher"), "__module__", "").startswith("rigdyn_kernels.adaptive")
          and e.data["dispatcher"].py_func.__name__ == "solve"))
"""


def test_processes_starting_together_compile_an_integrator_once(tmp_path):
    """Two processes that need the same generated integrator at once: one compiles it, the other
    waits for the lock and loads the machine code (before the lock, both compiled it)."""
    env = dict(os.environ, RIGDYN_KERNEL_DIR=str(tmp_path / "kernels"), NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    runs = [subprocess.Popen([sys.executable, "-c", SOLVE_ONCE], env=env, stdout=subprocess.PIPE, text=True)
            for _ in range(2)]
    counts = sorted(int(run.communicate()[0].split()[-1]) for run in runs)
    assert all(run.returncode == 0 for run in runs)
    assert counts == [0, 1]
