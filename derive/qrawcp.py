"""QRAWCP coefficient matching for a plant ``num/den`` of order n, (3.11)-(3.21).

Conventions (ERRATA.md, Chapter 3; docs/architecture.md):

- plant ``G = b0/den``, ``den = s^n + a_{n-1}s^{n-1} + ... + a0`` (monic);
- LQR on the canonical form (3.12) with ``B = e_n``: closed loop (3.15)/(3.17)
  ``det(sI - A + BK) = s^n + c_{n-1}s^{n-1} + ... + c0``, ``c_i = a_i + k_{i+1}``,
  ``k_i = p_{i n}/r`` (the last row of P over r, (3.14));
- compensating factor ``(s + L)``; ``lam = -L`` is the added pole's location (negative = stable);
- target (3.16)/(3.18) ``T(s) = (s + L)(s^n + ... + c0)``, ``T_j = c_{j-1} + L c_j``
  (``c_n = 1``, ``c_{-1} = 0``);
- achieved PID loop (3.19) ``s den + b0 (Kd s^2 + Kp s + Ki)``: ``A_0 = b0 Ki``,
  ``A_1 = a0 + b0 Kp``, ``A_2 = a1 + b0 Kd``, ``A_j = a_{j-1}`` (j = 3..n), ``A_{n+1} = 1``.

A PID has three gains and the added pole one more unknown, but the loop has n + 1 free
coefficients, so for n >= 3 not every coefficient can be matched: each rule says which ones are,
and :class:`Matching` carries the residual (target - achieved) on the others.

Rules: ``kd`` (n = 2; Kd given, L from s^2 -- Example 1, (3.53)-(3.54) corrected),
``value`` (L given), ``dominant`` (L = -M Re(dominant LQR pole), supplied numerically as L: the
same formulas as ``value``; Example 2), ``coefficient`` (L from the s^n coefficient, then
``lam = -L + delta``; for delta = 0 this is the generic (3.21); the solar tracker adds delta),
``s3`` (L from the s^3 coefficient; Example 3/4, (3.62)-(3.63)).  ``pi=True`` (QRAWCP-PI):
Kd = 0, and the kd/coefficient/s3 rules take L from the s^2 coefficient.

Plants with zeros (``m = deg num >= 1``, :func:`matching` with ``m``): the plant is
``num/den``, ``num = b_m s^m + ... + b1 s + b0`` (coefficients ``b0..b_m`` low first, den monic);
the LQR is the same (controllable canonical form of ``den`` with ``B = e_n``; the output row
``C = [b0, b1, ..., b_m, 0, ...]`` does not enter it), so the target (3.16) is unchanged, and the
achieved loop is the full (3.19), ``s den + num (Kd s^2 + Kp s + Ki)``:
``A_j = a_{j-1} + b_j Ki + b_{j-1} Kp + b_{j-2} Kd`` (``b_k = 0`` outside ``0..m``).  Every
coefficient is still linear in the unknowns (L, Kp, Ki, Kd), so each rule matches the same powers
as for the all-pole plant: the gains from s^0, s^1, s^2 (a triangular system with diagonal
``b0``, so ``b0 = num(0) != 0`` is needed: a plant zero at s = 0 would be cancelled by the
integrator and leave a closed-loop pole at s = 0), and L from the rule's anchor power (now a
combination of L and the gains, solved after the gains are written in terms of L).  Relative
degree 1 (``m = n - 1``): the s^{n+1} coefficient ``1 + b_{n-1} Kd`` is not matched (its residual
``-b_{n-1} Kd`` is reported).  Relative degree 0 (``m = n``) is refused for the PID (the ideal
derivative on a biproper plant makes the loop transfer improper; the loop polynomial would have
degree n + 2 against the target's n + 1) and allowed for the PI design (its s^{n+1} coefficient
``1 + b_n Kp`` is unmatched).  For ``m = 0`` the matching is the all-pole one above, unchanged.

The solving is done by SymPy (``linsolve``: the matched equations are linear in the unknowns).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from types import MappingProxyType, SimpleNamespace

import sympy

from derive.checks import not_derivation, verified_by
from derive.errors import InputError

__all__ = [
    "RULES",
    "Matching",
    "plant_symbols",
    "numerator_symbols",
    "P_symbols",
    "matching",
    "in_terms_of_P",
    "target_in_terms_of_P",
    "thesis_3_21",
    "example1_as_printed",
]

RULES = ("kd", "value", "dominant", "coefficient", "s3")
GAINS = ("L", "Kp", "Ki", "Kd")


@not_derivation("an accessor of the module's SymPy symbols")
@functools.cache
def plant_symbols(n: int) -> SimpleNamespace:
    """Symbols for order n: ``a`` (a0..a_{n-1}), ``c`` (c0..c_{n-1}), ``b0``, ``L``, ``lam``,
    ``Kp``, ``Ki``, ``Kd``, ``delta``, ``r``.

    Parameters
    ----------
    n : int
        The plant order.

    Examples
    --------
    >>> plant_symbols(2).a
    (a0, a1)
    """
    return SimpleNamespace(
        n=n,
        a=sympy.symbols(f"a0:{n}", real=True),
        c=sympy.symbols(f"c0:{n}", real=True),
        b0=sympy.Symbol("b0", real=True),
        L=sympy.Symbol("L", real=True),
        lam=sympy.Symbol("lambda", real=True),
        Kp=sympy.Symbol("K_p", real=True),
        Ki=sympy.Symbol("K_i", real=True),
        Kd=sympy.Symbol("K_d", real=True),
        delta=sympy.Symbol("delta", real=True),
        r=sympy.Symbol("r", positive=True),
    )


@not_derivation("an accessor of the module's SymPy symbols")
@functools.cache
def numerator_symbols(m: int) -> tuple:
    """``(b0, b1, ..., b_m)``: the numerator coefficients, low power first (``b0`` is the symbol
    of :func:`plant_symbols`, the all-pole plant's gain).

    Parameters
    ----------
    m : int
        The numerator degree.
    """
    return tuple(sympy.Symbol(f"b{k}", real=True) for k in range(m + 1))


@not_derivation("an accessor of the module's SymPy symbols")
@functools.cache
def P_symbols(n: int) -> sympy.Matrix:
    """The symmetric Riccati solution ``P`` with entries ``p_jk`` (1-based, ``p_jk = p_kj``).

    Parameters
    ----------
    n : int
        The order (P is n x n).

    Examples
    --------
    >>> P_symbols(2)
    Matrix([
    [p11, p12],
    [p12, p22]])
    """
    def entry(i, j):
        lo, hi = min(i, j) + 1, max(i, j) + 1
        return sympy.Symbol(f"p{lo}{hi}" if n < 10 else f"p{lo}_{hi}", real=True)

    return sympy.Matrix(n, n, entry)


@dataclass(frozen=True, eq=False)
class Matching:
    """The symbolic QRAWCP design for one (n, rule, pi).

    - ``formulas``: {"L", "lam", "Kp", "Ki", "Kd"} in terms of the inputs only
      (a_i, c_i, b0 and, depending on the rule, L, Kd, delta) -- what the code generator uses;
    - ``staged``: the same with the gains written in terms of the symbol L (easier to read);
    - ``matched``: the powers of s whose coefficients are matched exactly (low first);
    - ``anchor``: the power L is taken from (None when L is given);
    - ``residual``: {power: target - achieved} for every power 0..n not in ``matched`` (and
      n + 1 where the numerator reaches it: relative degree 1, or 0 with the PI);
    - ``target``/``achieved``: {power: coefficient} for powers 0..n+1 (symbols L, K's free);
    - ``inputs``: the arguments of the generated code, ``a0..a_{n-1}, c0..c_{n-1}, b0..b_m, L,
      Kd, delta``; ``m``: the numerator degree (0: all-pole).
    """

    n: int
    rule: str
    pi: bool
    formulas: MappingProxyType
    staged: MappingProxyType
    matched: tuple
    anchor: int | None
    residual: MappingProxyType
    target: MappingProxyType
    achieved: MappingProxyType
    inputs: tuple
    m: int = 0

    def latex(self, staged: bool = True) -> dict[str, str]:
        """{name: LaTeX of the right-hand side}; ``staged`` writes the gains in terms of L.
        Also ``residual_s<j>`` for every unmatched power.  (Cached: a fresh dict each call.)

        Parameters
        ----------
        staged : bool, optional
            Write the gains in terms of ``L`` (else in the plant's symbols).
        """
        return dict(_latex(self, bool(staged)))


@functools.cache
def _latex(m: Matching, staged: bool) -> tuple:
    src = m.staged if staged else m.formulas
    out = [(k, sympy.latex(v)) for k, v in src.items()]
    out += [(f"residual_s{p}", sympy.latex(v)) for p, v in m.residual.items()]
    return tuple(out)


def _target(S) -> dict[int, sympy.Expr]:
    n = S.n
    c = list(S.c) + [sympy.Integer(1)]
    out = {}
    for j in range(n + 2):
        lower = c[j - 1] if j >= 1 else 0
        upper = c[j] if j <= n else 0
        out[j] = sympy.expand(lower + S.L * upper)
    return out


def _achieved(S, pi: bool) -> dict[int, sympy.Expr]:
    n = S.n
    a = list(S.a) + [sympy.Integer(1)]
    out = {j: (a[j - 1] if j >= 1 else sympy.Integer(0)) for j in range(n + 2)}
    out[0] += S.b0 * S.Ki
    out[1] += S.b0 * S.Kp
    if not pi:
        out[2] += S.b0 * S.Kd
    return out


def _solve_linear(eqs, unknowns) -> dict:
    sol = sympy.linsolve(eqs, list(unknowns))
    if not isinstance(sol, sympy.FiniteSet) or len(sol) != 1:
        raise ArithmeticError(f"matched equations have no unique solution: {sol}")
    (vals,) = sol
    return {u: sympy.cancel(v) for u, v in zip(unknowns, vals, strict=True)}


def _kind(rule: str) -> str:
    kind = str(rule).split(":", 1)[0].strip().lower()
    if kind not in RULES:
        raise InputError(
            f"unknown rule {rule!r}: use kd, value:X, coefficient, s3 or dominant:M"
        )
    return kind


@verified_by(
    "tests/test_qrawcp.py::test_value_rule_properties",
    "tests/test_qrawcp.py::test_anchor_rules_properties",
    "tests/test_qrawcp.py::test_matching_with_zeros_solves_the_full_loop_polynomial",
    equations=("3.11", "3.12", "3.13", "3.14", "3.15", "3.16", "3.17", "3.18", "3.19", "3.20",
               "3.21"),
)
def matching(n: int, rule: str, pi: bool = False, m: int = 0) -> Matching:
    """The cached symbolic QRAWCP matching for plant order n (>= 2), numerator degree ``m``
    (0: all-pole ``b0/den``; 1..n-1, or n for the PI design: a plant with zeros) and a rule.

    ``rule`` is one of :data:`RULES` (a ``"value:X"``/``"dominant:M"`` suffix is ignored here:
    the number enters as the symbol L).  Raises :class:`InputError` for a rule that does not
    apply to this order (``kd`` needs n = 2 unless ``pi``; ``coefficient`` needs n >= 3 unless
    ``pi``; ``s3`` needs n >= 3 unless ``pi``) and for a biproper plant (``m = n``) without
    ``pi``.

    Parameters
    ----------
    n : int
        The plant order (>= 2).
    rule : str
        The rule for the compensating pole, one of :data:`RULES`.
    pi : bool, optional
        The PI design (else PID).
    m : int, optional
        The numerator degree (0: an all-pole plant).

    Returns
    -------
    Matching

    Examples
    --------
    Order 2 with ``K_d`` given (3.49)-(3.54):

    >>> m = matching(2, "kd")
    >>> m.formulas["lam"], m.matched
    (-K_d*b0 - a1 + c1, (0, 1, 2))
    """
    if not isinstance(n, int) or isinstance(n, bool) or n < 2:
        raise InputError(f"QRAWCP needs a plant of order >= 2 (got {n})")
    if not isinstance(m, int) or isinstance(m, bool) or not 0 <= m <= n:
        raise InputError(f"the numerator degree must be in 0..{n} for order {n} (got {m})")
    if m == n and not pi:
        raise InputError(
            "a biproper plant (numerator degree = denominator degree) has no QRAWCP PID: the "
            "ideal derivative makes the loop transfer improper; use the QRAWCP-PI design (Kd = 0)"
        )
    kind = _kind(rule)
    if m == 0:
        return _matching(n, kind, bool(pi))
    return _matching_zeros(n, m, kind, bool(pi))


@functools.cache
def _matching(n: int, kind: str, pi: bool) -> Matching:
    S = plant_symbols(n)
    T = _target(S)
    A = _achieved(S, pi)
    eq = {j: T[j] - A[j] for j in range(n + 2)}
    gains = [S.Kp, S.Ki] + ([] if pi else [S.Kd])
    gain_powers = [0, 1] + ([] if pi else [2])
    anchor = None
    given_L = True
    L_expr = S.L

    if kind in ("value", "dominant"):
        sol = _solve_linear([eq[j] for j in gain_powers], gains)
        matched = list(gain_powers)
    elif kind == "kd" and not pi:
        _kd_order(n)
        sol = _solve_linear([eq[0], eq[1], eq[2]], [S.L, S.Kp, S.Ki])
        L_expr = sol.pop(S.L)
        given_L = False
        anchor = 2
        matched = [0, 1, 2]
    else:  # coefficient / s3 / PI kd-like: L from one coefficient that contains no gain
        anchor = _anchor(n, kind, pi)
        L0 = sympy.cancel(sympy.solve(eq[anchor], S.L)[0])
        L_expr = L0 - S.delta if kind == "coefficient" else L0
        given_L = False
        sol = _solve_linear([eq[j].subs(S.L, L_expr) for j in gain_powers], gains)
        matched = list(gain_powers) if kind == "coefficient" else sorted(gain_powers + [anchor])

    if kind == "kd" and not pi:
        staged_sol = _solve_linear([eq[0], eq[1]], [S.Kp, S.Ki])
    elif given_L:
        staged_sol = sol
    else:
        staged_sol = _solve_linear([eq[j] for j in gain_powers], gains)
    formulas = {"L": L_expr, "lam": -L_expr}
    staged = {"L": L_expr, "lam": -S.L}
    for name, sym in (("Kp", S.Kp), ("Ki", S.Ki), ("Kd", S.Kd)):
        if sym in sol:
            formulas[name] = sol[sym]
        else:  # Kd: an input (rule kd) or zero (PI)
            formulas[name] = sympy.Integer(0) if pi else S.Kd
        staged[name] = staged_sol.get(sym, formulas[name])

    subs = {S.L: formulas["L"], S.Kp: formulas["Kp"], S.Ki: formulas["Ki"], S.Kd: formulas["Kd"]}
    residual = {
        j: sympy.cancel(eq[j].subs(subs)) for j in range(n + 1) if j not in matched
    }
    inputs = tuple(S.a) + tuple(S.c) + (S.b0, S.L, S.Kd, S.delta)
    return Matching(
        n=n,
        rule=kind,
        pi=pi,
        formulas=MappingProxyType(formulas),
        staged=MappingProxyType(staged),
        matched=tuple(matched),
        anchor=anchor,
        residual=MappingProxyType(residual),
        target=MappingProxyType(T),
        achieved=MappingProxyType(A),
        inputs=inputs,
    )


def _achieved_zeros(S, b: tuple, pi: bool) -> dict[int, sympy.Expr]:
    """(3.19) for ``num = sum b_k s^k``: ``A_j = a_{j-1} + b_j Ki + b_{j-1} Kp + b_{j-2} Kd``."""
    n = S.n
    a = list(S.a) + [sympy.Integer(1)]

    def bk(k):
        return b[k] if 0 <= k < len(b) else sympy.Integer(0)

    out = {}
    for j in range(n + 2):
        v = a[j - 1] if j >= 1 else sympy.Integer(0)
        v += bk(j) * S.Ki + bk(j - 1) * S.Kp
        if not pi:
            v += bk(j - 2) * S.Kd
        out[j] = v
    return out


def _affine_at(v: sympy.Expr, L: sympy.Symbol, at: tuple | None) -> sympy.Expr:
    """``v`` (affine in ``L``, with a denominator free of ``L``: the gains and residuals once the
    gains are written in terms of L, whose denominators are powers of b0) at ``L = N/D``
    (``at = (N, D)``; None: L stays), as one fraction.  Done by polynomial products: a
    ``cancel`` of the substituted expression needs a multivariate gcd and takes minutes for
    n = 7."""
    num, den = sympy.fraction(sympy.together(v))
    p = sympy.Poly(num, L)
    if p.degree() > 1 or L in den.free_symbols:
        raise ArithmeticError(f"not affine in {L}: {v}")
    p1, p0 = p.coeff_monomial(L), p.coeff_monomial(1)
    if at is None:
        return sympy.expand(p0 + p1 * L) / den
    N, D = at
    return sympy.expand(p0 * D + p1 * N) / sympy.expand(den * D)


def _kd_order(n: int) -> None:
    if n != 2:
        raise InputError(
            f"rule kd applies to 2nd-order plants only (this plant has order {n}); "
            "use rule s3, coefficient, value:X or dominant:M"
        )


def _anchor(n: int, kind: str, pi: bool) -> int:
    """The power that fixes L for the rules coefficient/s3 (and kd, PI): as in :func:`_matching`."""
    if pi:
        return 2
    if kind == "coefficient":
        if n == 2:
            raise InputError(
                "rule coefficient needs order >= 3: for a 2nd-order plant the s^2 "
                "coefficient contains Kd; use rule kd with a given Kd"
            )
        return n
    if n < 3:
        raise InputError(
            "rule s3 needs order >= 3; for a 2nd-order plant use rule kd with a given Kd")
    return 3


@functools.cache
def _matching_zeros(n: int, m: int, kind: str, pi: bool) -> Matching:
    """The matching for a plant with zeros (module docstring): the gains from the s^0..s^2 (PI:
    s^0, s^1) equations, written in terms of L (``staged``); L given (value, dominant), or from
    the anchor power's equation after the gains are substituted (kd, coefficient, s3, PI)."""
    S = plant_symbols(n)
    b = numerator_symbols(m)
    T = _target(S)
    A = _achieved_zeros(S, b, pi)
    eq = {j: T[j] - A[j] for j in range(n + 2)}
    gains = [S.Kp, S.Ki] + ([] if pi else [S.Kd])
    gain_powers = [0, 1] + ([] if pi else [2])
    anchor = None
    if kind == "kd" and not pi:
        _kd_order(n)
        staged_sol = _solve_linear([eq[0], eq[1]], [S.Kp, S.Ki])  # Kd given
        L_expr = _solve_linear([eq[2].subs(staged_sol)], [S.L])[S.L]
        anchor = 2
        at = sympy.fraction(sympy.together(L_expr))
        sol = {g: _affine_at(v, S.L, at) for g, v in staged_sol.items()}
        matched = [0, 1, 2]
    else:
        staged_sol = _solve_linear([eq[j] for j in gain_powers], gains)
        at = None
        if kind in ("value", "dominant"):
            L_expr = S.L
            sol = staged_sol
            matched = list(gain_powers)
        else:
            anchor = _anchor(n, kind, pi)
            L0 = _solve_linear([eq[anchor].subs(staged_sol)], [S.L])[S.L]
            L_expr = L0 - S.delta if kind == "coefficient" else L0
            at = sympy.fraction(sympy.together(L_expr))
            sol = {g: _affine_at(v, S.L, at) for g, v in staged_sol.items()}
            matched = list(gain_powers) if kind == "coefficient" else sorted(gain_powers + [anchor])

    formulas = {"L": L_expr, "lam": -L_expr}
    staged = {"L": L_expr, "lam": -S.L}
    for name, sym in (("Kp", S.Kp), ("Ki", S.Ki), ("Kd", S.Kd)):
        if sym in sol:
            formulas[name] = sol[sym]
        else:  # Kd: an input (rule kd) or zero (PI)
            formulas[name] = sympy.Integer(0) if pi else S.Kd
        staged[name] = staged_sol.get(sym, formulas[name])

    residual = {}
    for j in range(n + 2):
        if j in matched:
            continue
        v = _affine_at(eq[j].subs(staged_sol), S.L, at)
        if j <= n or v != 0:  # s^{n+1}: only where num (Kd s^2 + Kp s) reaches it
            residual[j] = v
    inputs = tuple(S.a) + tuple(S.c) + b + (S.L, S.Kd, S.delta)
    return Matching(
        n=n,
        rule=kind,
        pi=pi,
        formulas=MappingProxyType(formulas),
        staged=MappingProxyType(staged),
        matched=tuple(matched),
        anchor=anchor,
        residual=MappingProxyType(residual),
        target=MappingProxyType(T),
        achieved=MappingProxyType(A),
        inputs=inputs,
        m=m,
    )


def _c_to_P(n: int) -> dict:
    """``c_i = a_i + k_{i+1}`` with ``k_j = p_{j n}/r`` ((3.14), B = e_n)."""
    S = plant_symbols(n)
    P = P_symbols(n)
    return {S.c[i]: S.a[i] + P[i, n - 1] / S.r for i in range(n)}


@verified_by(
    "tests/test_derive_crosschecks.py::test_qrawcp_formulas_through_P_equal_the_numeric_design",
    equations=("3.53", "3.54", "3.63"),
)
def in_terms_of_P(m: Matching, staged: bool = False) -> dict[str, sympy.Expr]:
    """The matching's formulas with ``c_i = a_i + p_{i+1,n}/r`` substituted (for the report).

    For n = 2, rule kd this is the corrected (3.53)-(3.54); for n = 4, rule s3, (3.63).

    Parameters
    ----------
    m : Matching
        A matching (:func:`matching`).
    staged : bool, optional
        Write the gains in terms of ``L``.
    """
    sub = _c_to_P(m.n)
    src = m.staged if staged else m.formulas
    return {k: sympy.cancel(sympy.sympify(v).subs(sub)) for k, v in src.items()}


@verified_by(
    "tests/test_derive_crosschecks.py::test_qrawcp_formulas_through_P_equal_the_numeric_design",
    equations=("3.18", "3.52", "3.62"),
)
def target_in_terms_of_P(n: int) -> dict[int, sympy.Expr]:
    """Target coefficients (3.18)/(3.52)/(3.62) with the c_i written through P.

    Parameters
    ----------
    n : int
        The plant order.
    """
    S = plant_symbols(n)
    sub = _c_to_P(n)
    return {j: sympy.expand(v.subs(sub)) for j, v in _target(S).items()}


@not_derivation(
    "a transcription of the thesis's printed text (data, not derived); the derivation it is "
    "compared with carries the check"
)
def thesis_3_21() -> dict[str, sympy.Expr]:
    """The generic formulas (3.21) exactly as printed (thesis convention ``B = b0 e_n``,
    gains ``k1, k2, k3, k_n``, added factor ``(s + lambda')``):
    ``lambda' = -b0 k_n``, ``kp = k1 + lambda'(a1/b0 + k2)``, ``ki = lambda'(a0/b0 + k1)``,
    ``kd = k2 + lambda'(a2/b0 + k3)``.

    Returned symbols: ``k1, k2, k3, kn`` (``kn`` is ``k3`` when n = 3), ``a0, a1, a2, b0``.
    With ``c_i = a_i + b0 k_{i+1}`` these are the ``coefficient`` rule with delta = 0: the
    s^n coefficient fixes ``lambda' = a_{n-1} - c_{n-1} = -b0 k_n``, which is negative whenever
    ``b0 k_n > 0``, so the added pole at ``-lambda'`` is in the right half plane.
    """
    k1, k2, k3, kn = sympy.symbols("k1 k2 k3 k_n", real=True)
    a0, a1, a2 = sympy.symbols("a0 a1 a2", real=True)
    b0 = sympy.Symbol("b0", real=True)
    lam = -b0 * kn
    return {
        "lam_prime": lam,
        "Kp": k1 + lam * (a1 / b0 + k2),
        "Ki": lam * (a0 / b0 + k1),
        "Kd": k2 + lam * (a2 / b0 + k3),
    }


@not_derivation(
    "a transcription of the thesis's printed text (data, not derived); the derivation it is "
    "compared with carries the check"
)
def example1_as_printed() -> dict[str, sympy.Expr]:
    """Example 1's formulas as the thesis evaluated them ((3.53)-(3.54) with its slips):
    ``lam = Kd - p11`` (p11 where p22 belongs), ``Kp = p12 + lam (a1 + p12)``,
    ``Ki = lam (a1 + p12)`` (a1 where a2, our a0, belongs).  ``lam`` here is the magnitude L.

    Symbols: ``K_d``, ``p11``, ``p12``, ``a1`` (the s^1 coefficient of the monic denominator).
    """
    Kd = plant_symbols(2).Kd
    p11, p12 = sympy.symbols("p11 p12", real=True)
    a1 = plant_symbols(2).a[1]
    lam = Kd - p11
    return {"lam": lam, "Kp": p12 + lam * (a1 + p12), "Ki": lam * (a1 + p12)}
