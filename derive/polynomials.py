"""Closed-loop characteristic polynomials of PID loops, and small polynomial helpers (SymPy only).

A plant ``G(s) = num(s)/den(s)`` under the parallel PID ``C(s) = Kp + Ki/s + Kd s =
(Kd s^2 + Kp s + Ki)/s`` in unity negative feedback has the closed-loop poles at the roots of

    s*den(s) + num(s)*(Kd s^2 + Kp s + Ki)

(the denominator of ``C G/(1 + C G)``, no cancellation).  For the all-pole plants of Chapter 3
this is (3.19) (order n), (3.49) (``b0/(s^2 + a1 s + a2)``: ``s^3 + (a1 + Kd b0)s^2 +
(a2 + b0 Kp)s + b0 Ki``) and (3.61) (order 4).  Numeric root finding (Hurwitz tests) lives in
``numeric/``; this module stays symbolic.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import sympy

from derive.checks import not_derivation, verified_by
from derive.errors import InputError

__all__ = [
    "coeffs_low_first",
    "pi_loop_polynomial",
    "pid_loop_polynomial",
    "plant_coefficients",
    "poly_from_coeffs",
    "poly_from_roots",
]


def _symbol(s: sympy.Symbol | None) -> sympy.Symbol:
    return sympy.Symbol("s") if s is None else s


def _as_sympy(x: Any) -> sympy.Expr:
    """A SymPy object for a number or SymPy expression; text is refused (it would be eval'd)."""
    if isinstance(x, (str, bytes)):
        raise TypeError(
            "pass numbers or SymPy expressions, not text (parse text with derive.parse first)"
        )
    return sympy.sympify(x, strict=True)


@not_derivation("builds a sympy.Poly from a coefficient list")
def poly_from_coeffs(coeffs: Sequence[Any] | sympy.Poly, s: sympy.Symbol | None = None):
    """``sympy.Poly`` in ``s`` from coefficients, highest power first (numbers or expressions).

    A univariate ``Poly`` (in any generator) is re-expressed in ``s``.

    Parameters
    ----------
    coeffs : sequence or sympy.Poly
        The coefficients, highest power first, or a univariate ``Poly``.
    s : sympy.Symbol, optional
        The variable (``Symbol("s")`` when ``None``).

    Returns
    -------
    sympy.Poly
    """
    s = _symbol(s)
    if isinstance(coeffs, sympy.Poly):
        if len(coeffs.gens) != 1:
            raise ValueError("expected a univariate Poly")
        coeffs = coeffs.all_coeffs()
    items = [_as_sympy(c) for c in coeffs]
    if not items:
        raise ValueError("a polynomial needs at least one coefficient")
    n = len(items) - 1
    return sympy.Poly(sympy.Add(*(c * s ** (n - k) for k, c in enumerate(items))), s)


@verified_by(
    "tests/test_polynomials.py::test_roots_equal_python_control_closed_loop_poles",
    equations=("3.19",),
)
def pid_loop_polynomial(
    num: Sequence[Any],
    den: Sequence[Any],
    Kp: Any,
    Ki: Any,
    Kd: Any,
    s: sympy.Symbol | None = None,
) -> sympy.Poly:
    """Characteristic polynomial ``s*den(s) + num(s)*(Kd s^2 + Kp s + Ki)`` of the PID loop.

    The plant ``num/den`` (coefficient sequences, highest power first, numbers or SymPy
    expressions) under the parallel PID ``Kp + Ki/s + Kd s`` in unity feedback; (3.19) for an
    all-pole plant, (3.49) for order 2, (3.61) for order 4.  Gains may be numbers or symbols.
    ``den`` need not be monic; the result is not normalised.

    Parameters
    ----------
    num, den : sequence
        The plant's coefficients, highest power first (numbers or SymPy expressions).
    Kp, Ki, Kd : number or sympy.Expr
        The parallel PID gains.
    s : sympy.Symbol, optional
        The Laplace variable (``Symbol("s")`` when ``None``).

    Returns
    -------
    sympy.Poly
        ``s den(s) + num(s) (Kd s^2 + Kp s + Ki)`` in ``s``.

    Examples
    --------
    The plant ``1/(s+1)^2`` under ``Kp = 1, Ki = 2, Kd = 3``:

    >>> pid_loop_polynomial([1], [1, 2, 1], 1, 2, 3).all_coeffs()
    [1, 5, 2, 2]
    """
    s = _symbol(s)
    n = poly_from_coeffs(num, s).as_expr()
    d = poly_from_coeffs(den, s).as_expr()
    Kp, Ki, Kd = (_as_sympy(k) for k in (Kp, Ki, Kd))
    return sympy.Poly(sympy.expand(s * d + n * (Kd * s**2 + Kp * s + Ki)), s)


@verified_by(
    "tests/test_derive_crosschecks.py::test_pi_loop_polynomial_roots_are_the_feedback_poles",
    equations=("3.19",),
)
def pi_loop_polynomial(
    num: Sequence[Any],
    den: Sequence[Any],
    Kp: Any,
    Ki: Any,
    s: sympy.Symbol | None = None,
) -> sympy.Poly:
    """``s*den(s) + num(s)*(Kp s + Ki)``: :func:`pid_loop_polynomial` with ``Kd = 0`` (PI loop).

    Parameters
    ----------
    num, den : sequence
        The plant's coefficients, highest power first.
    Kp, Ki : number or sympy.Expr
        The PI gains.
    s : sympy.Symbol, optional
        The Laplace variable (``Symbol("s")`` when ``None``).

    Returns
    -------
    sympy.Poly
    """
    return pid_loop_polynomial(num, den, Kp, Ki, 0, s)


@not_derivation("reads a polynomial's coefficients, constant term first")
def coeffs_low_first(poly: sympy.Poly | Sequence[Any], degree: int | None = None) -> list:
    """Coefficients of ``poly`` from ``s^0`` up to ``s^degree``, zeros padded.

    ``poly`` is a ``sympy.Poly`` or a coefficient sequence (highest power first).  ``degree``
    defaults to the degree of ``poly``; a ``degree`` below it raises ``ValueError`` (the
    dropped coefficients would be lost silently).

    Parameters
    ----------
    poly : sympy.Poly or sequence
        The polynomial, or its coefficients highest power first.
    degree : int, optional
        The highest power returned (the degree of ``poly`` when ``None``).

    Returns
    -------
    list
        ``[c_0, c_1, ..., c_degree]``.

    Examples
    --------
    >>> coeffs_low_first([1, 2, 3], 4)
    [3, 2, 1, 0, 0]
    """
    if isinstance(poly, sympy.Poly):
        high_first = list(poly.all_coeffs())
    else:
        high_first = [_as_sympy(c) for c in poly]
    low = list(reversed(high_first))
    while len(low) > 1 and low[-1] == 0:
        low.pop()
    actual = len(low) - 1
    if degree is None:
        degree = actual
    if degree < actual and any(c != 0 for c in low[degree + 1 :]):
        raise ValueError(f"polynomial has degree {actual} > requested degree {degree}")
    low = low[: degree + 1]
    return low + [sympy.Integer(0)] * (degree + 1 - len(low))


@verified_by("tests/test_polynomials.py::test_poly_from_roots_round_trip")
def poly_from_roots(roots: Iterable[Any], s: sympy.Symbol | None = None) -> sympy.Poly:
    """Monic ``prod_i (s - r_i)`` as a ``sympy.Poly`` in ``s``.

    With the thesis's positive pole magnitudes ``lambda_i`` ((3.16), (3.30):
    ``prod (s + lambda_i)``) pass ``roots = [-lambda_i]``.  Complex roots are allowed (give
    conjugate pairs for real coefficients).

    Parameters
    ----------
    roots : iterable
        The roots ``r_i`` (numbers or expressions).
    s : sympy.Symbol, optional
        The variable (``Symbol("s")`` when ``None``).

    Returns
    -------
    sympy.Poly
        The monic polynomial with these roots.

    Examples
    --------
    >>> poly_from_roots([-1, -2]).all_coeffs()
    [1, 3, 2]
    """
    s = _symbol(s)
    expr = sympy.Integer(1)
    for r in roots:
        expr *= s - _as_sympy(r)
    return sympy.Poly(sympy.expand(expr), s)


@not_derivation("reads the coefficients of a plant object (input conversion)")
def plant_coefficients(plant: Any, *, symbolic: Iterable[str] | None = None,
                       what: str = "plant") -> tuple[list, list]:
    """``(num, den)`` coefficients (highest power first; SymPy numbers or expressions) of ONE
    plant object, for the symbolic functions that take a plant (:func:`derive.adaptive.law`,
    :func:`derive.routh.routh_analysis`):

    - a plant file (:class:`numeric.plant.PlantFile`: ``expressions`` and ``nominal_values()``):
      its coefficients, polynomials in the declared parameters; the parameters named in
      ``symbolic`` stay symbols and the others take their exact nominal values
      (``symbolic=None``: every parameter stays a symbol);
    - a :class:`derive.plantfile.PlantExpressions` (parameters as symbols), a
      :class:`derive.parse.Plant` (exact numbers), or any object with ``num`` and ``den``
      coefficient sequences.

    A python-control system is numeric and ``derive`` does not import python-control: convert it
    first, ``Plant(*as_num_den(G))`` (:func:`numeric.plant_input.as_num_den`; the floats' exact
    values).  Anything else raises a one-line :class:`InputError`.

    Parameters
    ----------
    plant : object
        A plant file, a :class:`derive.plantfile.PlantExpressions`, a :class:`derive.parse.Plant`
        or an object with ``num`` and ``den`` coefficient sequences.
    symbolic : iterable of str, optional
        For a plant file: the parameters kept as symbols (all when ``None``).
    what : str, optional
        The name of the input in error messages.

    Returns
    -------
    tuple of list
        ``(num, den)``, highest power first.

    Examples
    --------
    >>> from derive.parse import parse_plant
    >>> plant_coefficients(parse_plant("1", "(s+1)*(s+2)"))
    ([1], [1, 3, 2])
    """
    if type(plant).__module__.split(".")[0] == "control":
        raise InputError(f"{what}: a python-control system is numeric; convert it first, "
                         "e.g. derive.parse.Plant(*numeric.plant_input.as_num_den(G))")
    pe = getattr(plant, "expressions", None)
    if pe is not None and hasattr(plant, "nominal_values"):
        keep = set(pe.names) if symbolic is None else set(symbolic)
        unknown = keep - set(pe.names)
        if unknown:
            raise InputError(f"{what}: unknown parameter(s) {', '.join(sorted(unknown))} "
                             f"(declared: {', '.join(pe.names) or 'none'})")
        sub = {pe.symbol(k): v for k, v in plant.nominal_values().items() if k not in keep}
        return ([sympy.expand(c.xreplace(sub)) for c in pe.num],
                [sympy.expand(c.xreplace(sub)) for c in pe.den])
    num, den = getattr(plant, "num", None), getattr(plant, "den", None)
    if num is None or den is None or isinstance(plant, (str, bytes)):
        raise InputError(f"{what}: expected a plant object (a plant file, a "
                         f"derive.parse.Plant) or num and den, got {type(plant).__name__}")
    try:
        return list(num), list(den)
    except TypeError:
        raise InputError(f"{what}: its num and den must be coefficient sequences") from None
