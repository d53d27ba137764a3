"""pidkit.numeric — numpy, scipy and python-control computations.

May import :mod:`derive`; never imports :mod:`reports`.

Stable imports (each module's ``__all__`` is its public API)::

    from numeric.qrawcp import design           # QRAWCP PID; rule "auto" by default
    from numeric.lqr import lqr, canonical_form  # lqr(A, B, Q, R) or lqr(sys, Q, R)
    from numeric.plant_input import as_num_den  # any plant description -> (num, den)
    from numeric import as_num_den, QrawcpResult  # the same, shorter

A plant is accepted as ``(num, den)`` coefficient lists (highest power first), a SISO
python-control ``TransferFunction`` or ``StateSpace``, or an object with ``as_floats()``
(:class:`derive.parse.Plant`, a plant file).  :class:`~numeric.qrawcp.QrawcpResult` gives the
PID, the loop and the closed loop as python-control objects (``pid_tf()``, ``loop_tf()``,
``closed_loop_tf()``).  Every submodule is also reachable as an attribute (``numeric.qrawcp``)
without importing it first: it is imported on first use.
"""

import importlib
import pkgutil

#: Names re-exported from a submodule: {name: module}.
_EXPORTS = {
    "as_num_den": "numeric.plant_input",
    "QrawcpResult": "numeric.qrawcp",
    "LqrResult": "numeric.lqr",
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
