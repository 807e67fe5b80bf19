"""numba as the compiler of the harness's own Python: :func:`jit` compiles a function in
nopython mode with numba's on-disk cache, keyed also on the other source files it calls into.

numba keys a cached function on its own source file only: a cached function that calls a
compiled function of another file keeps the old copy of that callee after the other file
changes (numba's documented limitation). ``jit(calls=(module, ...))`` adds the contents of
those modules' files to the cache key, so a change to any of them recompiles the caller.

With numba's own switch ``NUMBA_DISABLE_JIT=1`` (read when numba is imported) :func:`jit`
returns the function unchanged: the same Python runs interpreted.

The cache lives in a ``__pycache__`` beside the source (an editable install: the checkout;
a wheel: site-packages) or, where that is not writable, in numba's per-user cache
directory; ``NUMBA_CACHE_DIR`` overrides both. Where no cache location is writable at all
(numba refuses ``cache=True`` then), the function is compiled in each process instead.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

import numba
from numba.core import caching

#: True when numba compiles (``NUMBA_DISABLE_JIT`` unset or 0).
ENABLED: bool = not numba.config.DISABLE_JIT
#: What runs, for ``metrics.json``'s ``code_paths``.
IMPLEMENTATION: str = "numba" if ENABLED else "python (interpreted)"


def _sources_digest(modules: Sequence[ModuleType]) -> str:
    """SHA-256 of the source files of ``modules``, in the given order."""
    h = hashlib.sha256()
    for mod in modules:
        h.update(Path(mod.__file__).read_bytes())
    return h.hexdigest()


class _CacheWithCallees(caching.FunctionCache):
    """numba's function cache with the callees' sources in every index key."""

    def __init__(self, py_func: Callable[..., Any], digest: str) -> None:
        super().__init__(py_func)
        self._callees_digest = digest

    def _index_key(self, sig, codegen):
        return (*super()._index_key(sig, codegen), self._callees_digest)


def jit(*, calls: Sequence[ModuleType] = ()) -> Callable[[Callable[..., Any]], Any]:
    """Decorator: ``numba.njit(cache=True)``, the cache also keyed on ``calls``' source files.

    Parameters
    ----------
    calls : the modules (other than the function's own) whose compiled functions it calls
    """

    def decorate(fn: Callable[..., Any]) -> Any:
        if not ENABLED:
            return fn
        try:
            if not calls:
                return numba.njit(cache=True)(fn)
            dispatcher = numba.njit(fn)
            dispatcher._cache = _CacheWithCallees(fn, _sources_digest(calls))
            return dispatcher
        except RuntimeError:  # "cannot cache function ...: no locator available": compiled per process
            return numba.njit(fn)

    return decorate


def entry_point(dispatcher: Any, *example_args: Any) -> Callable[..., Any]:
    """The compiled code of ``dispatcher`` for the types of ``example_args``, compiled (or
    loaded from the cache) now, callable without the dispatcher's resolution of the
    argument types (for an array of a structured dtype that costs about a microsecond an
    argument: numpy hashes the dtype). Later calls must pass arguments of exactly those
    types. Interpreted: the function itself.
    """
    if not ENABLED:
        return dispatcher
    sig = tuple(numba.typeof(a) for a in example_args)
    dispatcher.compile(sig)
    return dispatcher.overloads[sig].entry_point
