"""Strict JSON for the command line: what ``pidkit ... --json`` writes is always valid JSON.

Python's :func:`json.dumps` writes ``NaN`` and ``Infinity``, which are not JSON.  The command
runner (:mod:`reports.cli`) passes every result through :func:`strict` first:

- an infinite float becomes the string ``"inf"`` or ``"-inf"`` (documented in the README: a gain
  margin with no phase crossover, an unbounded interval end where a command does not use
  ``null``);
- a NaN is never written: it means a computation failed, so :func:`strict` raises
  :class:`derive.errors.NumericalError` naming where in the result it sits (exit status 2);
- numpy scalars and arrays become Python numbers and lists (so the same rules apply to them).
"""

from __future__ import annotations

import json
import math
from typing import Any

from derive.errors import NumericalError


def _number(x: float, where: str) -> float | str:
    if math.isnan(x):
        raise NumericalError(
            f"numerical failure: the result has no value (NaN) at {where or 'the top level'}; "
            "the inputs are probably outside what double precision can represent")
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return x


def strict(obj: Any, where: str = "") -> Any:
    """``obj`` with infinities as ``"inf"``/``"-inf"`` strings; :class:`NumericalError` on a NaN."""
    if isinstance(obj, bool) or obj is None or isinstance(obj, str | int):
        return obj
    if isinstance(obj, float):
        return _number(obj, where)
    if isinstance(obj, dict):
        return {k: strict(v, f"{where}.{k}" if where else str(k)) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [strict(v, f"{where}[{i}]") for i, v in enumerate(obj)]
    tolist = getattr(obj, "tolist", None)  # numpy scalars and arrays
    if callable(tolist):
        return strict(tolist(), where)
    return obj


def dumps(obj: Any, **kwargs) -> str:
    """:func:`json.dumps` of :func:`strict` ``(obj)`` with ``allow_nan=False``."""
    return json.dumps(strict(obj), allow_nan=False, sort_keys=True, **kwargs)
