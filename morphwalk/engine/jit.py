"""Compiling the equation functions once, for the kernel, from their own source.

The equation modules (``control/``, ``feet/``, ``geometry/``, ``dynamics.py``, ``paths/arcs.py``) are
plain Python functions that take floats or numpy arrays. The kernel calls *compiled twins* of them:
:func:`twin` makes, from the very same code object, a function whose keyword-only parameters are
ordinary ones (numba cannot bind keyword-only parameters) and whose globals point at compiled
twins of what it calls: the elementwise helpers of :mod:`morphwalk._xp` become their scalar
``math`` forms and the ``1 + κΔw`` guard returns the ratio (the kernel checks it and records a
geometry fall, rather than raising). So each equation has one source, and the Python function and
its compiled twin cannot drift apart.

``NUMBA_DISABLE_JIT=1`` turns every compiled function back into plain Python (same code, same
results; slow, for debugging).

The compiled code is cached on disk (``cache=True``): next to the sources when that folder is
writable, else in ``NUMBA_CACHE_DIR`` (:mod:`morphwalk.engine` sets it to ``~/.cache/morphwalk/numba``
when the package folder is read-only and nothing else was chosen).
"""

from __future__ import annotations

import functools
import importlib.abc
import math
import sys
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numba

#: True when ``NUMBA_DISABLE_JIT=1``: everything runs as plain Python.
DISABLED: bool = bool(numba.config.DISABLE_JIT)

#: The parts of the package compiled code comes from (folders and modules of ``morphwalk``): the cache
#: of every compiled function of the package is stamped with all of their files (see below).
COMPILED_SOURCES = ("engine", "feet", "control", "geometry", "paths", "_xp.py", "commands.py", "dynamics.py",
                    "support.py", "simulator.py")

_PACKAGE = Path(__file__).resolve().parent.parent


def sources_stamp(package: Path = _PACKAGE, parts: tuple[str, ...] = COMPILED_SOURCES) -> tuple[Any, ...]:
    """Name, modification time and size of every ``.py`` file of ``parts`` of ``package``."""
    files: list[Path] = []
    for part in parts:
        path = package / part
        files += sorted(path.rglob("*.py")) if path.is_dir() else [path] if path.exists() else []
    return tuple((str(f.relative_to(package)), f.stat().st_mtime_ns, f.stat().st_size) for f in files)


@functools.lru_cache(maxsize=1)
def _stamp_once() -> tuple[Any, ...]:
    return sources_stamp()


@functools.cache
def _in_package(py_file: str) -> bool:
    """Whether ``py_file`` is a file of this package (resolved once per file)."""
    return Path(py_file).resolve().is_relative_to(_PACKAGE)


#: Cache folders found writable in this process.
_WRITABLE: set[str] = set()


def _stamp_the_package_cache() -> None:
    """numba's cache checks the file of a compiled function only, but the function's machine code holds
    the functions it calls from other files too: after an edit of ``feet/reach.py`` alone, the cached
    step would still run the former landing limit. So the package's functions are cached by locators
    whose stamp adds :func:`sources_stamp` (any edit of those files recompiles the engine once).
    Without those numba internals (another numba version) the cache is numba's own."""
    try:
        from numba.core import caching
        bases = (caching.UserProvidedCacheLocator, caching.InTreeCacheLocator, caching.UserWideCacheLocator)
        classes = caching.CacheImpl._locator_classes
    except (ImportError, AttributeError):
        return
    if any(getattr(c, "morphwalk", False) for c in classes):
        return

    class _PackageStamp:
        morphwalk = True

        def get_source_stamp(self) -> Any:
            return super().get_source_stamp(), _stamp_once()    # type: ignore[misc]

        @classmethod
        def from_function(cls, py_func: Any, py_file: str) -> Any:
            if not _in_package(py_file):
                return None
            return super().from_function(py_func, py_file)      # type: ignore[misc]

        def ensure_cache_path(self) -> None:
            # numba checks the folder is writable (a temporary file) for every compiled function;
            # once per folder and process is enough (about a hundred functions share a few folders)
            path = self.get_cache_path()                        # type: ignore[attr-defined]
            if path not in _WRITABLE:
                super().ensure_cache_path()                     # type: ignore[misc]
                _WRITABLE.add(path)

    classes[:0] = [type(f"Package{base.__name__}", (_PackageStamp, base), {}) for base in bases]


_stamp_the_package_cache()


def njit(func: Callable[..., Any] | None = None, **options: Any) -> Any:
    """``numba.njit`` with the engine's defaults: ``cache=True``; no fastmath (results equal Python's);
    no reference counting of arrays (the engine allocates nothing inside compiled code: scratch arrays
    are passed in), which spares the atomic increments at every call with an array argument; numpy's
    error model (a division by zero gives ±inf or NaN, as in numpy, instead of a check before every
    division that raises ``ZeroDivisionError``: the equations never divide by zero on valid states)."""
    options.setdefault("cache", True)
    options.setdefault("_nrt", False)
    options.setdefault("error_model", "numpy")
    if func is None:
        return lambda f: numba.njit(f, **options)
    return numba.njit(func, **options)


def _positional(func: types.FunctionType, glb: dict[str, Any]) -> types.FunctionType:
    """``func`` from the same code object with its keyword-only parameters made positional."""
    code = func.__code__
    n_pos, n_kw = code.co_argcount, code.co_kwonlyargcount
    flat = code.replace(co_argcount=n_pos + n_kw, co_kwonlyargcount=0)
    out = types.FunctionType(flat, glb, func.__name__, None, func.__closure__)
    names = code.co_varnames[: n_pos + n_kw]
    pos_defaults = list(func.__defaults__ or ())
    kw_defaults = func.__kwdefaults__ or {}
    # defaults of the flattened signature: those of the trailing parameters, as long as each has one
    first_pos_default = n_pos - len(pos_defaults)
    tail: list[Any] = []
    for j in range(len(names) - 1, -1, -1):
        name = names[j]
        if j >= n_pos and name in kw_defaults:
            tail.insert(0, kw_defaults[name])
        elif j < n_pos and j >= first_pos_default:
            tail.insert(0, pos_defaults[j - first_pos_default])
        else:
            break
    out.__defaults__ = tuple(tail) or None
    out.__qualname__ = func.__qualname__
    out.__module__ = func.__module__
    out.__doc__ = func.__doc__
    return out


_TWINS: dict[Any, Any] = {}


def _scalar_xp() -> types.ModuleType:
    """:mod:`morphwalk._xp` for floats only, compiled (the kernel never passes arrays)."""
    mod = types.ModuleType("morphwalk._xp_scalar")

    def is_array(*values: Any) -> bool:
        return False

    def maximum(a: float, b: float) -> float:
        return a if a > b else b

    def minimum(a: float, b: float) -> float:
        return a if a < b else b

    def where(cond: bool, a: float, b: float) -> float:
        return a if cond else b

    def any_true(cond: bool) -> bool:
        return bool(cond)

    for name, f in (("sqrt", math.sqrt), ("exp", math.exp), ("sin", math.sin), ("cos", math.cos),
                    ("tan", math.tan), ("atan2", math.atan2)):
        setattr(mod, name, f)
    for f in (maximum, minimum, where, any_true):
        setattr(mod, f.__name__, njit(f))
    mod.is_array = njit(is_array)
    return mod


def _unchecked_radius_ratio(delta_w: float, kappa: float) -> float:
    """``1 + κΔw`` without the check (the kernel tests it and records a geometry fall)."""
    return 1.0 + kappa * delta_w


def twin(func: Callable[..., Any]) -> Any:
    """The compiled twin of an equation function (made once; see the module docstring)."""
    if func in _TWINS:
        return _TWINS[func]
    assert isinstance(func, types.FunctionType), func
    if DISABLED:                       # plain Python: the same code, parameters made positional
        _TWINS[func] = _positional(func, func.__globals__)
        return _TWINS[func]
    from morphwalk import _xp
    from morphwalk.control import _checks

    glb = dict(func.__globals__)
    for name in func.__code__.co_names:
        value = glb.get(name)
        if value is _xp:
            glb[name] = _substitute("xp", _scalar_xp)
        elif value is _checks.radius_ratio:
            glb[name] = _substitute("radius_ratio", lambda: njit(_unchecked_radius_ratio))
        elif isinstance(value, types.FunctionType) and value.__module__.startswith("morphwalk"):
            glb[name] = twin(value)
    compiled = njit(_positional(func, glb))
    _TWINS[func] = compiled
    return compiled


_MADE: dict[str, Any] = {}


def _substitute(key: str, make: Callable[[], Any]) -> Any:
    if key not in _MADE:
        _MADE[key] = make()
    return _MADE[key]


def compiled_entry(func: Any) -> Callable[..., Any]:
    """The compiled code of ``func`` for the types it was last called with, without numba's dispatch
    (a few µs per call saved when Python calls it every control step); ``func`` itself before it was
    compiled or with ``NUMBA_DISABLE_JIT=1``."""
    signatures = getattr(func, "signatures", None)
    if DISABLED or not signatures:
        return func
    return func.overloads[signatures[-1]].entry_point


def recarray(array: Any) -> Any:
    """A structured array as the kernel wants it: as is when compiled, a record array in plain
    Python (``NUMBA_DISABLE_JIT=1``; attribute access to fields then works the same way)."""
    import numpy as np

    return array.view(np.recarray) if DISABLED else array


class _NoScipyLinalg(importlib.abc.MetaPathFinder):
    """An import finder that makes ``scipy.linalg`` unimportable while it is on ``sys.meta_path``."""

    def find_spec(self, name: str, path: Any = None, target: Any = None) -> None:
        if name == "scipy.linalg" or name.startswith("scipy.linalg."):
            raise ModuleNotFoundError(f"{name} is held back while numba starts (engine.jit.start_numba)",
                                      name=name)
        return None


def start_numba(*, with_scipy: bool = True) -> None:
    """Load numba's typing and lowering registries now (numba does it on the first compiled call).

    Among them, ``numba.np.arraymath`` imports ``scipy.linalg`` when SciPy is installed (about 0.2 s)
    only to learn whether ``np.convolve`` and ``np.correlate`` may call BLAS in compiled code; the
    engine uses neither. ``with_scipy=False`` holds ``scipy.linalg`` back during that import, so numba
    takes its own loop for those two: for a process morphwalk owns (the command line), not for a
    library import (another user of numba in the process would see that choice). ``scipy.linalg``
    stays importable afterwards. Nothing happens when numba started already, ``scipy.linalg`` is
    loaded, or with ``NUMBA_DISABLE_JIT=1``.
    """
    if DISABLED or "numba.np.arraymath" in sys.modules:
        return
    finder = None if with_scipy or "scipy.linalg" in sys.modules else _NoScipyLinalg()
    if finder is not None:
        sys.meta_path.insert(0, finder)
    try:
        from numba.core.registry import cpu_target

        cpu_target.target_context.refresh()
    finally:
        if finder is not None:
            sys.meta_path.remove(finder)


__all__ = ["COMPILED_SOURCES", "DISABLED", "compiled_entry", "njit", "recarray", "sources_stamp", "start_numba",
           "twin"]
