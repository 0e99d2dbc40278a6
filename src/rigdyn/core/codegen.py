"""Generated, disk-cached compiled code: one source file per system structure and integrator.

numba caches a compiled function next to the file that defines it, but not functions built from
closures at run time. So the integrators are source templates (``integrate/templates``), completed
for each system by a header that imports the system's kernels by name and writes its constants out.
The file is named by a hash of its text and of the kernels' code, so an edited model gets a new file
(numba alone would not notice a change in a callee defined elsewhere), and later processes load the
machine code from numba's cache instead of compiling again.

Kernels that cannot be imported by name (defined in a script's ``__main__``, a notebook or a
closure) are written out too: their source, without the decorator, and the values they read
(numbers, arrays, numpy and math, the compiled functions they call) as literals, in a module of their
own that the system's module imports by name. Their file is named by a hash of that text, so an
edited constant or closure value gives a new file. A kernel whose source cannot be read, or which
reads a value that cannot be written as a literal (any other object), still works: its module is
compiled in memory, without the disk cache, with a warning saying why.

The files live in ``$RIGDYN_KERNEL_DIR`` (default ``~/.cache/rigdyn/kernels``), as the package
``rigdyn_kernels``; deleting the folder is always safe.
"""

from __future__ import annotations

import __future__
import ast
import cmath
import dis
import hashlib
import importlib
import inspect
import math
import os
import sys
import textwrap
import types
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numba
import numpy as np

try:
    import fcntl
except ImportError:  # Windows: processes may compile a module side by side
    fcntl = None

PACKAGE = "rigdyn_kernels"


def kernel_dir() -> Path:
    return Path(os.environ.get("RIGDYN_KERNEL_DIR", Path.home() / ".cache" / "rigdyn" / "kernels"))


def importable_name(fn: Any) -> tuple[str, str] | None:
    """(module, name) under which ``fn`` can be imported, or None."""
    py = getattr(fn, "py_func", fn)
    module, name = getattr(py, "__module__", None), getattr(py, "__qualname__", "")
    if not module or module == "__main__" or "." in name or "<" in name:
        return None
    try:
        found = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError):
        return None
    return (module, name) if found is fn else None


def _code_text(code: types.CodeType) -> str:
    """Bytecode, constants and names of ``code`` and of the code nested in it (comprehensions), without
    the addresses that ``repr`` gives nested code objects, so the same in every process."""
    consts = repr(code.co_consts)
    if any(isinstance(c, types.CodeType) for c in code.co_consts):
        consts = "(" + ", ".join(_code_text(c) if isinstance(c, types.CodeType) else repr(c)
                                 for c in code.co_consts) + ")"
    return "|".join([code.co_code.hex(), consts, repr(code.co_names)])


class _Sorted(str):
    """A set written with its items sorted (a set's own order changes from process to process)."""

    def __repr__(self) -> str:
        return self


def _option_text(options: dict[str, Any]) -> str:
    """The numba options of a kernel as text that is the same in every process."""
    def stable(value: Any) -> Any:
        if isinstance(value, (set, frozenset)) and value:
            return _Sorted("{" + ", ".join(sorted(repr(v) for v in value)) + "}")
        return value

    return repr(sorted(((k, stable(v)) for k, v in options.items()), key=lambda kv: kv[0]))


def _fingerprint(fn: Any, seen: set[int] | None = None) -> str:
    """The code of a kernel, the global constants it reads and the compiled functions it calls."""
    seen = set() if seen is None else seen
    py = getattr(fn, "py_func", fn)
    code = getattr(py, "__code__", None)
    if code is None or id(fn) in seen:
        return ""
    seen.add(id(fn))
    parts = [_code_text(code)]
    # inline, fastmath, error_model... change the machine code as much as the source does
    parts.append(_option_text(getattr(fn, "targetoptions", {})))
    for name in code.co_names:
        value = getattr(py, "__globals__", {}).get(name)
        if hasattr(value, "py_func"):
            parts.append(_fingerprint(value, seen))
        elif isinstance(value, np.ndarray) and value.size > np.get_printoptions()["threshold"]:
            # repr leaves out the middle of a large array
            parts.append(f"{name}={value.dtype}{value.shape}{hashlib.sha256(value.tobytes()).hexdigest()}")
        elif isinstance(value, (int, float, complex, str, bytes, tuple, np.ndarray, np.generic)):
            # numba freezes global values into the machine code: an edited constant needs a new file
            parts.append(f"{name}={value!r}")
    return "|".join(parts)


class Unwritable(ValueError):
    """Why a value or a kernel cannot be written out as source."""


def _literal(value: Any) -> str:
    """Python source that evaluates to ``value`` (with ``math`` and ``np`` imported).

    Raises
    ------
    Unwritable
        For anything but numbers, strings, None, tuples of them and numeric numpy arrays.
    """
    if type(value) is np.ndarray:
        if value.dtype.kind not in "biufc" or not value.dtype.isnative:
            raise Unwritable(f"an array of dtype {value.dtype}")
        if value.dtype.kind in "fc" and not np.isfinite(value).all():  # exact bits, nan and inf included
            text = (f"np.frombuffer(bytes.fromhex({value.tobytes().hex()!r}), dtype=np.{value.dtype})"
                    f".reshape({value.shape!r}).copy()")
        else:
            text = f"np.array({value.tolist()!r}, dtype=np.{value.dtype})"
        # the layout is part of the array's numba type
        return f"np.asfortranarray({text})" if value.ndim > 1 and not value.flags.c_contiguous else text
    if isinstance(value, np.generic):
        if value.dtype.kind not in "biufc":
            raise Unwritable(f"a numpy {value.dtype}")
        return f"np.{'bool_' if value.dtype.kind == 'b' else value.dtype}({_literal(value.item())})"
    # exact types: a subclass (an IntEnum member, a namedtuple) is not what its literal makes
    if type(value) is float and not math.isfinite(value):
        return "math.inf" if value > 0 else ("-math.inf" if value < 0 else "math.nan")
    if type(value) is complex and not cmath.isfinite(value):
        return f"complex({_literal(value.real)}, {_literal(value.imag)})"
    if type(value) is tuple:
        return "(" + ", ".join(_literal(v) for v in value) + ("," if len(value) == 1 else "") + ")"
    if value is None or type(value) in (bool, int, float, complex, str, bytes):
        return repr(value)
    raise Unwritable(f"a value of type {type(value).__name__}")


# --- kernels defined in scripts, notebooks and closures -------------------------------------------------

SCRIPT_HEADER = """\
# Generated by rigdyn.core.codegen from {name} in {file}: do not edit (delete the folder to regenerate).
from __future__ import annotations

import math
import numba
import numpy as np
"""

# modules a kernel may read as globals: their functions are numba's, fixed by its version
_MODULES = {"math": math, "cmath": cmath, "numpy": np, "numba": numba}


class _Script:
    """The text of a generated kernel module: its global bindings and its functions."""

    def __init__(self) -> None:
        # the names the header binds (annotations: by the __future__ import)
        self.values: dict[str, Any] = {"math": math, "numba": numba, "np": np, "annotations": __future__.annotations}
        self.imports: list[str] = []
        self.bindings: list[str] = []
        self.functions: list[str] = []
        self.aliases: list[str] = []
        self.callees: list[Any] = []  # importable compiled functions read: their code enters the name
        self.written: set[int] = set()

    def bind(self, name: str, value: Any) -> bool:
        """Reserve ``name`` for ``value``; False when it is bound to that value already.

        Raises
        ------
        Unwritable
            When ``name`` is bound to another value (two closures' variables of one name).
        """
        if name not in self.values:
            self.values[name] = value
            return True
        if not _same(self.values[name], value):
            raise Unwritable(f"it reads two different values named {name!r}")
        return False

    def body(self) -> str:
        """The module after its header: bindings, functions, aliases."""
        blocks = ["".join(f"{line}\n" for line in lines) for lines in (self.imports, self.bindings)]
        aliases = "".join(f"{line}\n" for line in self.aliases)
        return "\n".join(filter(None, [*blocks, "\n".join(self.functions), aliases]))


def _same(a: Any, b: Any) -> bool:
    if a is b:
        return True
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.dtype == b.dtype
                and a.shape == b.shape and a.tobytes() == b.tobytes())
    try:
        return type(a) is type(b) and _literal(a) == _literal(b)
    except Unwritable:
        return False


def _import(module: str, name: str, alias: str) -> str:
    return f"from {module} import {name}" + (f" as {alias}" if alias != name else "")


def _import_path(value: Any) -> tuple[str, str] | None:
    """(module, name) of an object importable by name (a function, a class, a ufunc), or None."""
    module, name = getattr(value, "__module__", None), getattr(value, "__qualname__", getattr(value, "__name__", ""))
    if not isinstance(module, str) or module == "__main__" or not isinstance(name, str) or "<" in name or not name:
        return None
    try:
        found: Any = importlib.import_module(module)
        for part in name.split("."):
            found = getattr(found, part)
    except (ImportError, AttributeError):
        return None
    return (module, name) if found is value else None


def _globals_read(code: types.CodeType) -> set[str]:
    """Names ``code`` (and the code nested in it) reads as globals."""
    names = {i.argval for i in dis.get_instructions(code) if i.opname in ("LOAD_GLOBAL", "LOAD_NAME")}
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _globals_read(const)
    return names


# code flags that say what a function does; not where it was defined (nested) or under which futures
_FLAGS = 0xFFFF & ~inspect.CO_NESTED


def _same_code(a: types.CodeType, b: types.CodeType) -> bool:
    """Whether two code objects do the same (line numbers, nesting and future flags aside)."""
    def key(c: types.CodeType) -> tuple:
        return (c.co_code, c.co_names, c.co_varnames, c.co_freevars, c.co_cellvars, c.co_argcount,
                c.co_posonlyargcount, c.co_kwonlyargcount, c.co_flags & _FLAGS, len(c.co_consts))

    if key(a) != key(b):
        return False
    for x, y in zip(a.co_consts, b.co_consts):
        if isinstance(x, types.CodeType) and isinstance(y, types.CodeType):
            if not _same_code(x, y):
                return False
        elif type(x) is not type(y) or repr(x) != repr(y):
            return False
    return True


def _function_source(py: types.FunctionType) -> str:
    """The source of ``py`` as a module-level function, without its decorators.

    Raises
    ------
    Unwritable
        When the source cannot be read, or is not the code ``py`` runs (a file edited since).
    """
    if py.__name__ == "<lambda>":
        raise Unwritable("it is a lambda")
    if py.__defaults__ or py.__kwdefaults__:
        raise Unwritable("it has default arguments")
    try:
        lines, _ = inspect.getsourcelines(py)
    except (OSError, TypeError):
        raise Unwritable("its source cannot be read") from None
    source = textwrap.dedent("".join(lines))
    try:
        tree = ast.parse(source)
    except SyntaxError:
        raise Unwritable("its source does not parse on its own") from None
    node = tree.body[0] if len(tree.body) == 1 else None
    if not isinstance(node, ast.FunctionDef) or node.name != py.__name__:
        raise Unwritable("its source is not one function definition")
    source = "".join(source.splitlines(keepends=True)[node.lineno - 1:])  # from the def: no decorators
    if not any(_same_code(c, py.__code__) for c in _compiled_as_defined(py, lines[node.lineno - 1:])):
        raise Unwritable("its source file differs from the code that runs (edited since?)")
    return source


def _compiled_as_defined(py: types.FunctionType, lines: list[str]) -> Iterator[types.CodeType]:
    """The code of the function definition ``lines``, compiled as where ``py`` was defined: inside a
    function for an indented one (a closure's free variables are that function's locals), in a
    module that imports the modules ``py`` reads (or not: Python compiles a call of an imported
    module's function otherwise)."""
    indent = lines[0][: len(lines[0]) - len(lines[0].lstrip())]
    body = "".join(lines)
    if indent:
        body = "def __rigdyn_outer__():\n" + "".join(f"{indent}{v} = None\n" for v in py.__code__.co_freevars) + body
    modules = [n for n in sorted(_globals_read(py.__code__)) if isinstance(py.__globals__.get(n), types.ModuleType)]
    for imports in ([f"import {n}\n" for n in modules], []) if modules else ([],):
        try:
            code = compile("".join(imports) + body, py.__code__.co_filename, "exec", dont_inherit=True)
        except SyntaxError:
            return
        found = [c for c in code.co_consts if isinstance(c, types.CodeType)]
        if indent:
            found = [c for f in found for c in f.co_consts if isinstance(c, types.CodeType)]
        yield from (c for c in found if c.co_name == py.__name__)


def _option_source(value: Any) -> str:
    if isinstance(value, (set, frozenset)):  # fastmath flags
        return "{" + ", ".join(sorted(_literal(v) for v in value)) + "}" if value else "set()"
    if isinstance(value, dict):  # parallel options
        return "{" + ", ".join(f"{_literal(k)}: {_option_source(v)}" for k, v in sorted(value.items())) + "}"
    return _literal(value)


def _decorator(fn: Any) -> str:
    """The decorator that compiles ``fn`` again, with its options and the disk cache."""
    if fn.locals:
        raise Unwritable("it declares the types of its locals")
    try:
        keywords = "".join(f", {k}={_option_source(v)}" for k, v in sorted(fn.targetoptions.items())
                           if k != "nopython")  # njit's own
    except Unwritable as why:
        raise Unwritable(f"a numba option of it is {why}") from None
    return f"numba.njit(cache=True{keywords})"


def _write_function(fn: Any, script: _Script) -> None:
    """Add ``fn`` to ``script``, with the values it reads and the non-importable functions it calls."""
    if id(fn) in script.written:
        return
    if not isinstance(fn, numba.core.dispatcher.Dispatcher):
        raise Unwritable(f"{getattr(fn, '__name__', fn)!r} is not a numba function")
    if fn.signatures and not fn._can_compile:
        raise Unwritable(f"{fn.py_func.__name__} was compiled for declared signatures only")
    py = fn.py_func
    script.written.add(id(fn))
    source = _function_source(py)
    decorator = _decorator(fn)
    script.bind(py.__name__, fn)
    cells = dict(zip(py.__code__.co_freevars, py.__closure__ or ()))
    names = sorted(_globals_read(py.__code__) | set(cells))
    for name in names:
        if name in cells:
            try:
                value = cells[name].cell_contents
            except ValueError:
                raise Unwritable(f"its closure variable {name!r} is not set") from None
        elif name in py.__globals__:
            value = py.__globals__[name]
        else:
            continue  # a builtin (range, min...), or a name numba will report as undefined
        _write_value(name, value, script, "closure variable" if name in cells else "global")
    script.functions.append(f"\n{source.rstrip()}\n\n\n{py.__name__} = {decorator}({py.__name__})\n")


def _write_value(name: str, value: Any, script: _Script, what: str) -> None:
    """Bind ``name`` to ``value`` in ``script``: an import, a literal or a written function."""
    if isinstance(value, numba.core.dispatcher.Dispatcher):
        where = importable_name(value)
        if where is not None:
            if script.bind(name, value):
                script.imports.append(_import(*where, name))
                script.callees.append(value)
            return
        _write_function(value, script)
        if name != value.py_func.__name__ and script.bind(name, value):
            script.aliases.append(f"{name} = {value.py_func.__name__}")
        return
    if isinstance(value, types.ModuleType):
        if value.__name__.split(".")[0] not in _MODULES:
            raise Unwritable(f"it reads the module {value.__name__} (only {', '.join(_MODULES)} are written out)")
        if script.bind(name, value):
            script.imports.append(f"import {value.__name__}" + (f" as {name}" if name != value.__name__ else ""))
        return
    where = None
    if type(value) not in (int, float, complex, str, bytes, tuple, np.ndarray) and not isinstance(value, np.generic):
        # a function, class or ufunc of an importable module, or a name of numpy, math or numba
        where = _import_path(value) or next(((m.__name__, name) for m in _MODULES.values()
                                             if getattr(m, name, None) is value), None)
    if where is not None:
        if script.bind(name, value):
            script.imports.append(_import(*where, name))
        return
    try:
        text = _literal(value)
    except Unwritable as why:
        raise Unwritable(f"its {what} {name!r} is {why}, not a literal") from None
    if script.bind(name, value):
        script.bindings.append(f"{name} = {text}")


def script_kernel(fn: Any) -> tuple[str, str]:
    """Write a kernel that cannot be imported by name into a generated module of its own.

    Returns
    -------
    (module, name) : tuple of str
        Where the written kernel can be imported from.

    Raises
    ------
    Unwritable
        Saying why the kernel cannot be written out.
    """
    script = _Script()
    _write_function(fn, script)
    py = fn.py_func
    body = script.body()
    # named without the header, which names the file it came from: a notebook's cells are files
    # whose names change with each kernel process
    digest = hashlib.sha256("\n".join([body, *(_fingerprint(c) for c in script.callees)]).encode())
    stem = f"kernel_{py.__name__}_{digest.hexdigest()[:20]}"
    _load(stem, SCRIPT_HEADER.format(name=py.__qualname__, file=py.__code__.co_filename) + "\n" + body)
    return f"{PACKAGE}.{stem}", py.__name__


def kernel_reference(fn: Any) -> tuple[str, str] | None:
    """(module, name) under which ``fn`` can be imported: its own module, or a generated one holding its
    source (:func:`script_kernel`); None, with a warning saying why, when neither exists."""
    found = importable_name(fn)
    if found is not None:
        return found
    try:
        return script_kernel(fn)
    except Unwritable as why:
        name = getattr(getattr(fn, "py_func", fn), "__qualname__", repr(fn))
        warnings.warn(f"rigdyn: kernel {name} is compiled in memory in every process, not cached on disk: {why}",
                      stacklevel=2)
        return None


HEADER = """\
# Generated by rigdyn.core.codegen: do not edit (delete the folder to regenerate).
import math
import numba
import numpy as np
from rigdyn.errors import Status

# nogil: threads of a process (sweeps, executors) can run kernels side by side. "inline" helpers are
# left to LLVM's inliner (rare calls: jumps, resets); helpers called at every stage with many arrays
# are the integrators' "glue" (rigdyn.integrate.assemble.LEAN), which LLVM inlines, because such a
# call copies every array descriptor and costs more than the stage's arithmetic.
# error_model="numpy": a division by zero gives inf/nan (ending the run as NON_FINITE) instead of a
# Python exception, whose check in every division made ensemble loops several times slower.
jit = numba.njit(cache={cache}, nogil=True, error_model="numpy")
inline = numba.njit(cache={cache}, nogil=True, error_model="numpy")
"""


def compile_module(name: str, source: str, kernels: dict[str, Any], constants: dict[str, Any]) -> types.ModuleType:
    """A module of ``source`` with ``kernels`` and ``constants`` bound as globals.

    Parameters
    ----------
    name : str
        Prefix of the generated module's name.
    source : str
        Python source using ``jit``, ``inline`` and ``parallel`` as decorators.
    kernels : dict
        Global name -> numba function used by ``source``.
    constants : dict
        Global name -> int, float, bool, str or numpy array (written out as literals).
    """
    cached = os.environ.get("RIGDYN_KERNEL_CACHE", "1") != "0"
    references = {alias: kernel_reference(fn) for alias, fn in kernels.items()} if cached else {}
    cached = cached and all(references.values())
    lines = [HEADER.format(cache=cached)]
    if cached:
        lines += [f"from {m} import {n} as {alias}" for alias, (m, n) in sorted(references.items())]
    lines += [f"{k} = {_literal(v)}" for k, v in constants.items()]
    text = "\n".join(lines) + "\n\n" + source
    if not cached:
        module = types.ModuleType(f"{PACKAGE}.{name}_dynamic")
        module.__dict__.update(kernels)
        exec(compile(text, f"<rigdyn {name}>", "exec"), module.__dict__)
        return module
    # a written-out kernel enters by its module's name (a hash of its text) and its code
    written = {a: getattr(importlib.import_module(m), n) for a, (m, n) in references.items()}
    digest = hashlib.sha256("\n".join([text, *(_fingerprint(written[a]) for a in sorted(kernels))]).encode())
    return _load(f"{name}_{digest.hexdigest()[:20]}", text)


_READY: set[int] = set()  # entry points compiled or loaded in this process through ready()


def ready(fn: Any, args: tuple) -> Any:
    """``fn``, a generated module's entry point, compiled (or loaded from numba's disk cache) for the
    types of ``args``.

    numba compiles at the first call and shares nothing between processes until its cache file is
    written, so processes that start together (the workers of ``rigdyn reproduce``, Dask workers)
    each compiled the same integrator at once: in a cold ``reproduce --quick`` two of them did so
    for the two largest modules. The first compile in each process therefore runs under a lock on
    ``<module>.py.lock`` beside the generated file: one process compiles, the others wait and then load
    its machine code. Later calls cost a set lookup. A module compiled in memory (no file) is left
    to numba.
    """
    if id(fn) in _READY:
        return fn
    module = sys.modules.get(getattr(fn, "__module__", ""))
    path = getattr(module, "__file__", None)
    if path is not None and fcntl is not None:
        signature = tuple(numba.typeof(a) for a in args)
        with open(f"{path}.lock", "a") as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes, or the process dies
            except OSError:  # a file system without locks: compile side by side, as numba would
                pass
            fn.compile(signature)
    _READY.add(id(fn))
    return fn


def _load(stem: str, text: str) -> types.ModuleType:
    """Import ``rigdyn_kernels.<stem>``, writing it with ``text`` first if it is not on disk."""
    folder = kernel_dir() / PACKAGE
    path = folder / f"{stem}.py"
    if not path.exists():
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "__init__.py").touch()
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        try:  # atomic and exclusive: concurrent processes see the whole file or none, and a file
            os.link(tmp, path)  # written first stays as it is (numba's cache keys on its time stamp)
        except FileExistsError:
            pass
        except OSError:  # a file system without hard links
            os.replace(tmp, path)
        finally:
            tmp.unlink(missing_ok=True)
    root = str(kernel_dir())
    if root not in sys.path:
        sys.path.append(root)
    importlib.invalidate_caches()
    package = importlib.import_module(PACKAGE)
    if str(folder) not in list(package.__path__):  # the kernel folder changed within this process
        package.__path__.append(str(folder))
    return importlib.import_module(f"{PACKAGE}.{stem}")
