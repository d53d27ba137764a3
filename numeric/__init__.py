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

from derive._lazy import lazy_namespace

#: Names re-exported from a submodule: {name: module}.
_EXPORTS = {
    "as_num_den": "numeric.plant_input",
    "QrawcpResult": "numeric.qrawcp",
    "LqrResult": "numeric.lqr",
}

__all__, __getattr__, __dir__ = lazy_namespace(__name__, __path__, _EXPORTS)
