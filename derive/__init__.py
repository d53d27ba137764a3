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

from derive._lazy import lazy_namespace

#: Names re-exported from a submodule: {name: module}.
_EXPORTS = {
    "InputError": "derive.errors",
    "NumericalError": "derive.errors",
    "parse_plant": "derive.parse",
    "parse_poly": "derive.parse",
    "Plant": "derive.parse",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, __path__, _EXPORTS)
