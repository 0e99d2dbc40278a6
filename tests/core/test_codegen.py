"""Generated kernel modules: written once per text, cached on disk, in memory for closures."""

import numba
import numpy as np

from rigdyn.core import codegen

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


def test_closures_compile_in_memory(tmp_path, monkeypatch):
    monkeypatch.setenv("RIGDYN_KERNEL_DIR", str(tmp_path))
    scale = 3.0

    @numba.njit
    def local(x):
        return scale * x

    module = codegen.compile_module("probe", SOURCE, {"draw": local}, {"gain": np.float64(1.0)})
    assert module.twice(1.0) == 6.0
    assert not (tmp_path / codegen.PACKAGE).exists()


def test_numba_options_enter_the_fingerprint():
    """The same source compiled with another option (inline, fastmath) is other machine code."""
    def body(x):
        return 2.0 * x

    plain, inlined = numba.njit(body), numba.njit(inline="always")(body)
    assert codegen._fingerprint(plain) != codegen._fingerprint(inlined)
    assert codegen._fingerprint(plain) == codegen._fingerprint(numba.njit(body))
