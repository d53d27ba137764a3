"""One place that turns any plant description into ``(num, den)`` float arrays.

:func:`as_num_den` accepts, for a SISO continuous-time plant ``G(s) = num(s)/den(s)``:

- ``num, den`` given separately, or a ``(num, den)`` pair: each a list/array of coefficients
  (highest power first), a single number (a constant), or a string read by the project's safe
  parser (:func:`derive.parse.parse_poly`: ``"1 12 20.02 0"``, ``"(s+1)^4"``; never ``eval``);
- a python-control ``TransferFunction`` or ``StateSpace`` (SISO, continuous time);
- any object with ``as_floats() -> (num, den)`` (:class:`derive.parse.Plant`, the plant-file
  object), with ``to_tf()`` (returning any of these), or with numeric ``num``/``den`` attributes
  (e.g. ``scipy.signal.TransferFunction``).

It returns ``(num, den)`` as 1-D float arrays, highest power first, leading zeros stripped, not
normalised (``monic=True`` divides both by the leading denominator coefficient), and raises
:class:`~derive.errors.InputError` with one line for anything else: a non-finite coefficient, a
zero numerator ("zero gain"), a constant denominator (order 0; accepted with ``static=True``, a
static gain, for the simulator and the loop measures), an improper plant, a MIMO or
discrete-time system, a plant object together with a ``den``.  Every numeric function that takes
a plant converts it here (docs/architecture.md, "Plants: one conversion").

State space ``(A, B, C, D)``: ``den = det(sI - A)`` and ``num = det(sI - A + BC) - det(sI - A) +
D den`` (the SISO identity behind :func:`scipy.signal.ss2tf`), each characteristic polynomial
expanded from the eigenvalues (:func:`numpy.poly`).  Expanding ``prod (s - lambda_i)`` rounds
the coefficient of ``s^{n-k}`` by about ``eps e_k(|lambda|)`` (``e_k`` the elementary symmetric
function of the root magnitudes); a coefficient of ``den`` or of the difference ``num`` below
:data:`SS_ROUNDING` ``eps`` times that bound summed over both polynomials is set to zero, so a
structurally zero coefficient (``CB = 0`` for relative degree >= 2, a pole or a zero at s = 0)
is not kept as a ``1e-16`` that would change the plant's relative degree or its zero at the
origin.  Nothing is cancelled: a non-minimal realisation gives a non-minimal ``(num, den)`` (its
hidden modes are real and stay visible to a design).
"""

from __future__ import annotations

import sys

import numpy as np

from derive.errors import InputError
from numeric.validate import coefficients

__all__ = ["as_num_den", "is_plant"]

#: Rounding allowance (in units of eps times the terms' size) of the state-space numerator.
SS_ROUNDING = 64.0

_FORMS = ("a plant is (num, den) coefficient lists (or strings), a python-control "
          "TransferFunction or StateSpace, or an object with as_floats()")


def _control_types() -> tuple:
    """``(TransferFunction, StateSpace)`` when python-control is imported (an object cannot be
    one of its systems otherwise, so it is never imported just to check)."""
    if "control" not in sys.modules:
        return ()
    import control

    return (control.TransferFunction, control.StateSpace)


def is_plant(obj) -> bool:
    """True when ``obj`` is a single plant object :func:`as_num_den` takes without a ``den``
    (a control system, or an object with ``as_floats``/``to_tf`` or ``num``/``den``), as
    opposed to a coefficient list.

    Parameters
    ----------
    obj : object
        Any value.

    Examples
    --------
    >>> import control
    >>> is_plant([1, 2]), is_plant(control.tf(1, [1, 1]))
    (False, True)
    """
    types = _control_types()
    if types and isinstance(obj, types):
        return True
    if isinstance(obj, (str, bytes, list, tuple, np.ndarray)):
        return False
    return any(hasattr(obj, a) for a in ("as_floats", "to_tf")) or (
        hasattr(obj, "num") and hasattr(obj, "den"))


def _siso_ct(sys_, what: str) -> None:
    ni, no = getattr(sys_, "ninputs", 1), getattr(sys_, "noutputs", 1)
    if ni != 1 or no != 1:
        raise InputError(f"{what} must be SISO (this system has {ni} inputs and {no} outputs)")
    dt = getattr(sys_, "dt", 0)
    if dt not in (0, None) and dt is not False:
        raise InputError(f"{what} must be continuous-time (this system has dt = {dt})")


def _from_state_space(A, B, C, D, what: str, static: bool = False
                      ) -> tuple[np.ndarray, np.ndarray]:
    try:
        A, B, C, D = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (A, B, C, D))
    except (TypeError, ValueError):
        raise InputError(f"{what}: the state-space matrices must be numeric") from None
    n = A.shape[0] if A.size else 0
    if n == 0:
        if static and D.shape == (1, 1):
            return D[0].copy(), np.ones(1)
        raise InputError(f"{what} has no states (order 0): a plant needs at least one pole")
    if A.shape != (n, n) or B.shape != (n, 1) or C.shape != (1, n) or D.shape != (1, 1):
        raise InputError(f"{what} must be a SISO state space (A n x n, B n x 1, C 1 x n, D 1 x 1)")
    if not all(np.all(np.isfinite(x)) for x in (A, B, C, D)):
        raise InputError(f"{what} has a non-finite state-space entry")
    eig_open, eig_closed = np.linalg.eigvals(A), np.linalg.eigvals(A - B @ C)
    den = np.real(np.poly(eig_open))
    closed = np.real(np.poly(eig_closed))
    # the rounding of a product expansion: eps times e_k(|lambda|) (the same expansion with every
    # root replaced by its magnitude), for either polynomial
    size = np.poly(-np.abs(eig_open)).real + np.poly(-np.abs(eig_closed)).real
    tol = SS_ROUNDING * np.finfo(float).eps * size
    num = closed - den
    num[np.abs(num) <= tol] = 0.0
    den[np.abs(den) <= tol] = 0.0
    return num + D[0, 0] * den, den


def _coefficient_list(x, what: str) -> np.ndarray:
    if isinstance(x, str):
        from derive.parse import parse_poly

        return np.array([float(c) for c in parse_poly(x, what=what)])
    if isinstance(x, bytes):
        raise InputError(f"{what} must be coefficients or a string, not bytes")
    return coefficients(x, what)


def _pair(plant, what: str, depth: int = 0, static: bool = False):
    """``plant`` (no separate den) -> (num, den) raw objects."""
    if depth > 3:
        raise InputError(f"{what}: {_FORMS}")
    types = _control_types()
    if types and isinstance(plant, types[1]):  # StateSpace
        _siso_ct(plant, what)
        return _from_state_space(plant.A, plant.B, plant.C, plant.D, what, static)
    if types and isinstance(plant, types[0]):  # TransferFunction
        _siso_ct(plant, what)
        return np.asarray(plant.num[0][0], dtype=float), np.asarray(plant.den[0][0], dtype=float)
    if hasattr(plant, "as_floats"):
        return _pair(tuple(plant.as_floats()), what, depth + 1, static)
    if isinstance(plant, (tuple, list)) and len(plant) == 2 and not all(
            isinstance(v, (int, float, np.number)) and not isinstance(v, bool) for v in plant):
        return plant[0], plant[1]
    if isinstance(plant, (tuple, list)) and len(plant) == 2:
        raise InputError(f"{what}: two numbers are ambiguous; give (num, den) as lists, "
                         "e.g. ([2], [1, 3])")
    if hasattr(plant, "num") and hasattr(plant, "den") and not isinstance(plant, (str, bytes)):
        _siso_ct(plant, what)
        return plant.num, plant.den
    if hasattr(plant, "to_tf"):
        return _pair(plant.to_tf(), what, depth + 1, static)
    raise InputError(f"{what}: {_FORMS} (got {type(plant).__name__})")


def as_num_den(plant, den=None, *, monic: bool = False, static: bool = False,
               what: str = "plant") -> tuple[np.ndarray, np.ndarray]:
    """``(num, den)`` float arrays of a proper SISO plant (see the module docstring for the forms
    accepted).  ``den`` given: ``plant`` is the numerator.  ``monic``: divide both by the leading
    denominator coefficient.  ``static``: accept a constant denominator (a static gain, order 0:
    the simulator and the loop measures take one).  ``what`` names the input in error
    messages.

    Parameters
    ----------
    plant : object
        The plant in any accepted form (module docstring), or the numerator when ``den`` is given.
    den : object, optional
        The denominator.
    monic : bool, optional
        Divide both by the leading denominator coefficient.
    static : bool, optional
        Accept a constant denominator.
    what : str, optional
        The name of the input in error messages.

    Returns
    -------
    num, den : ndarray

    Examples
    --------
    >>> import control
    >>> num, den = as_num_den(control.tf([2], [2, 4, 2]), monic=True)
    >>> num.tolist(), den.tolist()
    ([1.0], [1.0, 2.0, 1.0])
    >>> [a.tolist() for a in as_num_den("1", "(s+1)^2")]
    [[1.0], [1.0, 2.0, 1.0]]
    """
    if den is None:
        num_raw, den_raw = _pair(plant, what, static=static)
    else:
        if is_plant(plant):
            raise InputError(f"{what}: give either a plant object or num and den, not both "
                             "(after a plant object, pass the other arguments by keyword)")
        num_raw, den_raw = plant, den
    num = _coefficient_list(num_raw, "numerator")
    d = _coefficient_list(den_raw, "denominator")
    if not np.any(d):
        raise InputError("the denominator is zero (the zero polynomial)")
    if not np.any(num):
        raise InputError("zero gain: the numerator is zero (the zero polynomial)")
    if d.size == 1 and not static:
        raise InputError("the denominator is a constant (order 0): a plant needs at least one pole")
    if num.size > d.size:
        raise InputError(f"improper {what}: numerator degree {num.size - 1} > denominator "
                         f"degree {d.size - 1}")
    if monic:
        lead = d[0]
        num, d = num / lead, d / lead
        if not (np.all(np.isfinite(num)) and np.all(np.isfinite(d))):
            raise InputError(f"{what}: normalising by the leading denominator coefficient "
                             f"{lead:g} overflows")
    return num, d
