"""Named data for the compiled autopilot: nested mappings of floats as numba-readable records.

The autopilot's equations (:mod:`controllers.autopilot.autopilot`) read their gains and
carry their state by name (``a.gains.roll.rate.p``, ``a.state.tecs.thr_integ``). This
module turns a nested mapping of floats (the gains dataclass's ``model_dump()``, the state's
initial values) into the object those names are read from:

- compiled (numba's JIT on, the default): a one-element NumPy structured array whose dtype
  is built from the mapping's keys, nested mappings as nested records. numba compiles
  attribute access on it to a load at a fixed offset, and the dtype is part of the
  compiled function's signature, so a new or renamed gain compiles (and caches) a new
  specialisation by itself, never a stale one;
- interpreted (``NUMBA_DISABLE_JIT=1``, numba's own switch): a one-element list holding a
  tree of :class:`types.SimpleNamespace` with the same names, which the same Python reads
  at the speed of attribute access (a NumPy record's field costs microseconds interpreted).

Either way ``data[0]`` is the root the equations read ``data[0].a.b`` from; Python code
outside them reaches parts and values by dotted name through :func:`node`,
:func:`get_field`, :func:`set_field` and :func:`flatten`.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from types import SimpleNamespace

import numpy as np

from harness.jit import ENABLED as JIT
from harness.jit import IMPLEMENTATION

__all__ = ["IMPLEMENTATION", "JIT", "Data", "dtype_of", "flatten", "get_field", "node", "record", "set_field"]

Data = np.ndarray | list
"""A :func:`record`: a one-element structured array (compiled) or a one-element list of a
namespace tree (interpreted)."""


def _layout(values: Mapping) -> tuple:
    """The names of a nested mapping, hashable: ``((key, layout or None), ...)``."""
    return tuple((k, _layout(v) if isinstance(v, Mapping) else None) for k, v in values.items())


@functools.cache
def _dtype(layout: tuple) -> np.dtype:
    return np.dtype([(k, np.float64 if sub is None else _dtype(sub)) for k, sub in layout], align=True)


def dtype_of(values: Mapping) -> np.dtype:
    """The aligned structured dtype of a nested mapping of floats (keys in order).

    One dtype object per layout: numba's dispatcher recognises an argument's type from a
    cache keyed by the dtype object, so records of equal layout share the object (a second,
    equal dtype costs about 6 us per call).
    """
    return _dtype(_layout(values))


def _as_tuple(values: Mapping) -> tuple:
    return tuple(_as_tuple(v) if isinstance(v, Mapping) else float(v) for v in values.values())


def _as_namespace(values: Mapping) -> SimpleNamespace:
    return SimpleNamespace(**{k: _as_namespace(v) if isinstance(v, Mapping) else float(v)
                              for k, v in values.items()})


def record(values: Mapping) -> Data:
    """The named data the equations read, from a nested mapping of floats (module docstring).

    Parameters
    ----------
    values : nested mapping, str -> float or mapping (every leaf converted with ``float``)

    Returns
    -------
    Data
        a one-element structured array of :func:`dtype_of` (JIT on), or a one-element list
        holding a :class:`~types.SimpleNamespace` tree (JIT off)
    """
    if JIT:
        return np.array([_as_tuple(values)], dtype=dtype_of(values))
    return [_as_namespace(values)]


def node(data: Data, path: str = ""):
    """The record or namespace at a dotted ``path`` (``"state.tecs"``; the root: ``""``) of a
    :func:`record`: what the equations are handed for a part (``rate_loop(g.roll.rate, ...)``).
    Writes into it reach ``data``."""
    n = data[0]
    for name in filter(None, path.split(".")):
        n = n[name] if isinstance(n, np.void) else getattr(n, name)
    return n


def get_field(data: Data, path: str) -> float:
    """The value at a dotted ``path`` (``"state.tecs.thr_integ"``) of a :func:`record`."""
    parent, _, leaf = path.rpartition(".")
    n = node(data, parent)
    return float(n[leaf] if isinstance(n, np.void) else getattr(n, leaf))


def set_field(data: Data, path: str, value: float) -> None:
    """Write ``value`` at a dotted ``path`` of a :func:`record`."""
    parent, _, leaf = path.rpartition(".")
    n = node(data, parent)
    if isinstance(n, np.void):
        n[leaf] = value
    else:
        setattr(n, leaf, float(value))


def flatten(data: Data, path: str = "") -> dict[str, float]:
    """Every value under the dotted ``path`` (the root: ``""``) by its dotted name below it."""
    out: dict[str, float] = {}

    def walk(n, prefix: str) -> None:
        for name in (n.dtype.names if isinstance(n, np.void) else tuple(vars(n))):
            child = n[name] if isinstance(n, np.void) else getattr(n, name)
            if isinstance(child, (np.void, SimpleNamespace)):
                walk(child, f"{prefix}{name}.")
            else:
                out[prefix + name] = float(child)

    walk(node(data, path), "")
    return out
