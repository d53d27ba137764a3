"""pidkit.derive — symbolic derivations (SymPy only).

Never imports :mod:`numeric` or :mod:`reports`.

Stable imports (each module's ``__all__`` is its public API)::

    from derive.parse import parse_plant, parse_poly   # the safe parser (no eval)
    from derive.qrawcp import matching                 # QRAWCP coefficient matching (3.11)-(3.21)
    from derive.errors import InputError               # the one error type for bad input
    from derive import InputError, parse_plant         # the same, shorter

Every submodule is also reachable as an attribute (``derive.routh``) without importing it first:
it is imported on first use.
"""

import importlib
import pkgutil

#: Names re-exported from a submodule: {name: module}.
_EXPORTS = {
    "InputError": "derive.errors",
    "NumericalError": "derive.errors",
    "parse_plant": "derive.parse",
    "parse_poly": "derive.parse",
    "Plant": "derive.parse",
}
_SUBMODULES = tuple(sorted(m.name for m in pkgutil.iter_modules(__path__)
                           if not m.name.startswith("_")))

__all__ = sorted(set(_SUBMODULES) | set(_EXPORTS))


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
