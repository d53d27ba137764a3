"""Load frequency control models (thesis Section 6.3, 6.4.1 Step 1, 6.4.1.3), derived from the
block diagram and checked against the printed equations (SymPy only).

Blocks (Fig. 6.3, Table 6.1; K_G = K_T = 1 as in Case 1):

* governor ``G_G = 1/(1 + s T_G)``, non-reheat turbine ``G_T = 1/(1 + s T_T)``;
* reheat turbine: the high-pressure stage ``1/(1 + s T_T)`` feeds the fraction ``c`` of the
  power directly and ``1 - c`` through the reheater ``1/(1 + s T_R)``:
  ``G_T = (c + (1 - c)/(1 + s T_R))/(1 + s T_T) = (c T_R s + 1)/((1 + s T_R)(1 + s T_T))``
  ((6.3) prints ``c T_R + 1``: ERRATA, decided symbolically in :func:`compare_printed`);
* power system ``G_P = K_P/(1 + s T_P)``, or ``1/(2 H s + D)`` in the New England model (6.33);
* droop ``1/R``; tie line ``ΔP_tie,i = (2 pi/s) sum_j T_ij (Δf_i - Δf_j)`` (6.6);
  ``ACE_i = B_i Δf_i + ΔP_tie,i`` (6.5).

The plants are *solved* from the block equations (a linear system in the Laplace variables,
:func:`area_equations`), not typed: ``Δf = G_P (ΔP_G - ΔP_d - ΔP_tie)``,
``ΔP_G = G_T ΔX_G``, ``ΔX_G = G_G (u - Δf/R)``.

API (cached)
------------
- ``symbols()`` -> namespace ``s K_P T_P T_G T_T T_R c R B H D T12 Kp Ki Kd u`` (and
  ``sigma``, ``K``, ``b0 b1 b2`` of (6.13)).
- ``governor()``, ``turbine(reheat=False)``, ``power_system(model="KP"|"inertia")``.
- ``open_loop(model)`` = ``G_G G_T G_P`` and ``plant(model)`` = the droop-closed plant of (6.1)
  solved from the block equations, for model ``"nonreheat" | "reheat" | "newengland"``.
- ``load_path(model, controller=None)`` = ``Δf/ΔP_d`` with ``u = -C Δf``
  (``-G_P/(1 + G_G G_T G_P (1/R + C))``, ERRATA simulation convention); ``controller`` a SymPy
  expression in ``s`` (default the ideal PID ``Kp + Ki/s + Kd s``).
- ``two_area(controller=None)`` -> dict of the closed-loop transfer functions ``Δf_i/ΔP_dj``,
  ``ΔP_tie1/ΔP_dj`` and ``ACE_i/ΔP_dj`` of two areas of the same kind with PIDs on ``-ACE_i``
  (areas' symbols suffixed 1, 2) and the isolated-area plant ``B_i G`` (6.7).
- ``generalised_6_13()`` -> namespace(K, b0, b1, b2, G) derived from (6.2) (monic denominator).
- ``state_space_6_14()`` -> (A, B, C) in the symbols ``b0 b1 b2 K`` (last row ``-b0 -b1 -b2``).
- ``characteristic_6_15()`` -> the PID loop polynomial ``s^4 + b2 s^3 + ...`` (monic).
- ``plant_state_space(reheat)`` -> the open multi-area plant ``(A, B, E, C)`` (control inputs,
  loads, outputs ACE/Δf/ΔP_tie) from the block equations, as state equations.
- ``loop_state_space(area_states, blocks, multi, describing, grc_governor)`` -> the closed LFC
  loop between its nonlinear blocks (PIDs on ``-ACE_i``, tie lines, loads) as matrices over
  the states and the block outputs (what :mod:`numeric.models.lfc` generates code from).
- ``printed_equations()`` / ``compare_printed()`` -> rows ``{equation, printed, derived, equal,
  note}`` for (6.1)-(6.4), (6.7), (6.13), (6.14), (6.15), (6.33).
"""

from __future__ import annotations

from functools import cache
from types import SimpleNamespace

import sympy

from derive.checks import not_derivation, verified_by
from derive.errors import InputError
from derive.plaintext import plain

__all__ = [
    "symbols",
    "governor",
    "turbine",
    "power_system",
    "area_equations",
    "open_loop",
    "plant",
    "load_path",
    "two_area",
    "generalised_6_13",
    "state_space_6_14",
    "characteristic_6_15",
    "plant_state_space",
    "loop_state_space",
    "printed_equations",
    "compare_printed",
]

_MODELS = ("nonreheat", "reheat", "newengland")


@not_derivation("an accessor of the module's SymPy symbols")
@cache
def symbols() -> SimpleNamespace:
    """The LFC symbols (all positive except ``s``, the PID gains (real) and ``u``)."""
    pos = {"positive": True}
    names = "K_P T_P T_G T_T T_R c R B H D T12 sigma K b0 b1 b2".split()
    ns = {n: sympy.Symbol(n, **pos) for n in names}
    ns.update(s=sympy.Symbol("s"), u=sympy.Symbol("u"),
              Kp=sympy.Symbol("Kp", real=True), Ki=sympy.Symbol("Ki", real=True),
              Kd=sympy.Symbol("Kd", real=True))
    return SimpleNamespace(**ns)


def _model(model: str) -> str:
    if model not in _MODELS:
        raise InputError(f"unknown LFC model {model!r}; choose one of {', '.join(_MODELS)}")
    return model


@verified_by(
    "tests/test_derive_crosschecks.py::test_lfc_blocks_against_python_control",
    equations=("6.1",),
)
def governor(S=None):
    """``G_G = 1/(1 + s T_G)``.

    Parameters
    ----------
    S : SimpleNamespace, optional
        The symbols to build from (default :func:`symbols`).

    Examples
    --------
    >>> governor()
    1/(T_G*s + 1)
    """
    S = S or symbols()
    return 1 / (1 + S.s * S.T_G)


@verified_by(
    "tests/test_derive_crosschecks.py::test_lfc_blocks_against_python_control",
    equations=("6.3",),
)
def turbine(reheat: bool = False, S=None):
    """Non-reheat ``1/(1 + s T_T)``; reheat: HP fraction ``c`` direct, ``1 - c`` through the
    reheater ``1/(1 + s T_R)`` (the physical model behind (6.3)), cancelled to one fraction.

    Parameters
    ----------
    reheat : bool, optional
        The reheat turbine (else the non-reheat one).
    S : SimpleNamespace, optional
        The symbols to build from (default :func:`symbols`).

    Examples
    --------
    >>> S = symbols()
    >>> sympy.factor(turbine(reheat=True))        # c T_R s + 1, not (6.3)'s c T_R + 1
    (T_R*c*s + 1)/((T_R*s + 1)*(T_T*s + 1))
    >>> sympy.cancel(turbine(reheat=True).subs(S.c, 1)) == turbine()
    True
    """
    S = S or symbols()
    hp = 1 / (1 + S.s * S.T_T)
    if not reheat:
        return hp
    return sympy.cancel(hp * (S.c + (1 - S.c) / (1 + S.s * S.T_R)))


@verified_by(
    "tests/test_derive_crosschecks.py::test_lfc_blocks_against_python_control",
    equations=("6.33",),
)
def power_system(kind: str = "KP", S=None):
    """``K_P/(1 + s T_P)`` (``kind="KP"``) or ``1/(2 H s + D)`` (``"inertia"``, (6.33)).

    Parameters
    ----------
    kind : {"KP", "inertia"}, optional
        The gain/time-constant form or the inertia/damping form (any other value: ``"KP"``).
    S : SimpleNamespace, optional
        The symbols to build from (default :func:`symbols`).

    Examples
    --------
    >>> power_system(), power_system("inertia")
    (K_P/(T_P*s + 1), 1/(D + 2*H*s))
    """
    S = S or symbols()
    if kind == "inertia":
        return 1 / (2 * S.H * S.s + S.D)
    return S.K_P / (1 + S.s * S.T_P)


def _blocks(model: str, S=None):
    S = S or symbols()
    model = _model(model)
    return (governor(S), turbine(model == "reheat", S),
            power_system("inertia" if model == "newengland" else "KP", S))


@verified_by(
    "tests/test_derive_crosschecks.py::test_lfc_blocks_against_python_control",
    equations=("6.1",),
)
def area_equations(model: str, S=None):
    """The block equations of one area (Fig. 6.3) as a list of expressions ``= 0`` in the
    unknowns ``(Δf, ΔP_G, ΔX_G)``, with inputs ``u``, ``ΔP_d`` and ``ΔP_tie``; returns
    ``(equations, unknowns, inputs)``.

    Parameters
    ----------
    model : {"nonreheat", "reheat", "newengland"}
        The area model (another name raises :class:`~derive.errors.InputError`).
    S : SimpleNamespace, optional
        The symbols to build from (default :func:`symbols`).

    Returns
    -------
    equations : list of sympy.Expr
        Three expressions, each ``= 0``.
    unknowns : tuple of sympy.Symbol
        ``(Df, P_G, X_G)``.
    inputs : SimpleNamespace
        ``u``, ``P_d``, ``P_tie``.

    Examples
    --------
    >>> eqs, unknowns, inputs = area_equations("nonreheat")
    >>> len(eqs), unknowns, inputs.P_tie
    (3, (Df, P_G, X_G), P_tie)
    """
    S = S or symbols()
    GG, GT, GP = _blocks(model, S)
    df, pg, xg, pd, pt = sympy.symbols("Df P_G X_G P_d P_tie")
    eqs = [df - GP * (pg - pd - pt), pg - GT * xg, xg - GG * (S.u - df / S.R)]
    return eqs, (df, pg, xg), SimpleNamespace(u=S.u, P_d=pd, P_tie=pt)


def _solve_area(model: str, S=None):
    eqs, unknowns, inp = area_equations(model, S)
    sol = sympy.solve(eqs, unknowns, dict=True)[0]
    return sol[unknowns[0]], inp


@verified_by(
    "tests/test_derive_crosschecks.py::test_lfc_blocks_against_python_control",
    equations=("6.1",),
)
@cache
def open_loop(model: str):
    """``G_G G_T G_P`` (droop not closed), cancelled.

    Parameters
    ----------
    model : {"nonreheat", "reheat", "newengland"}
        The area model (another name raises :class:`~derive.errors.InputError`).

    Examples
    --------
    >>> sympy.factor(open_loop("newengland"))
    1/((D + 2*H*s)*(T_G*s + 1)*(T_T*s + 1))
    """
    GG, GT, GP = _blocks(model)
    return sympy.cancel(GG * GT * GP)


@verified_by(
    "tests/test_lfc_models.py::test_symbolic_plants_equal_python_control_reductions",
    equations=("6.1", "6.2", "6.3", "6.4", "6.33"),
)
@cache
def plant(model: str):
    """``Δf/u`` with the droop closed (6.1), solved from the block equations (no load, no tie).

    Parameters
    ----------
    model : {"nonreheat", "reheat", "newengland"}
        The area model (another name raises :class:`~derive.errors.InputError`).

    Examples
    --------
    The static gain is ``K_P`` in parallel with the droop ``R``:

    >>> S = symbols()
    >>> sympy.factor(plant("nonreheat").subs(S.s, 0))
    K_P*R/(K_P + R)
    """
    df, inp = _solve_area(model)
    return sympy.cancel(sympy.diff(df, inp.u))


def _pid(S):
    return S.Kp + S.Ki / S.s + S.Kd * S.s


@verified_by(
    "tests/test_lfc_models.py::test_load_path_symbolic_equals_numeric_equals_feedback",
    "tests/test_lfc_models.py::test_linear_run_equals_forced_response_of_load_path",
)
@cache
def load_path(model: str, controller=None):
    """``Δf/ΔP_d`` with ``u = -C Δf`` (default the ideal PID), solved from the block equations.

    Parameters
    ----------
    model : {"nonreheat", "reheat", "newengland"}
        The area model (another name raises :class:`~derive.errors.InputError`).
    controller : sympy.Expr, optional
        ``C(s)`` in the symbol ``s`` of :func:`symbols` (default ``Kp + Ki/s + Kd s``).

    Examples
    --------
    An integral term rejects a load step: no steady-state frequency error.

    >>> S = symbols()
    >>> load_path("nonreheat").subs(S.s, 0)
    0
    >>> sympy.factor(load_path("nonreheat", controller=0).subs(S.s, 0))
    -K_P*R/(K_P + R)
    """
    S = symbols()
    C = _pid(S) if controller is None else sympy.sympify(controller, strict=True)
    eqs, unknowns, inp = area_equations(model, S)
    eqs = [e.subs(S.u, -C * unknowns[0]) for e in eqs]
    sol = sympy.solve(eqs, unknowns, dict=True)[0]
    return sympy.cancel(sympy.diff(sol[unknowns[0]], inp.P_d))


@verified_by(
    "tests/test_lfc_models.py::test_two_area_simulation_equals_symbolic_closed_loop",
    equations=("6.5", "6.6"),
)
@cache
def two_area(controller=None, model: str = "nonreheat"):
    """Two areas of ``model`` (symbols suffixed 1, 2) joined by the tie line (6.6) with
    ``T12``, each with its own PID on ``e_i = -ACE_i`` (6.5) (default ideal PIDs
    ``Kp_i + Ki_i/s + Kd_i s``).  Returns ``{"df1/Pd1", "df2/Pd1", "ptie1/Pd1", "ace1/Pd1",
    ... (and /Pd2), "denominator" (the common closed-loop denominator, not reduced), "plant1"
    (the isolated-area plant B_1 G_1 of (6.7)), "symbols"}``.  The fractions are expanded
    polynomials over the common denominator, not cancelled (a gcd of these multivariate
    polynomials is slow; equal as rational functions).

    Parameters
    ----------
    controller : sympy.Expr, optional
        A controller in ``s`` for both areas (default the ideal PIDs, each with its own gains).
    model : {"nonreheat", "reheat", "newengland"}, optional
        The model of both areas.
    """
    S = symbols()
    s = S.s
    per = []
    for i in (1, 2):
        names = {n: sympy.Symbol(f"{n}{i}", positive=True)
                 for n in ("K_P", "T_P", "T_G", "T_T", "T_R", "c", "R", "B", "H", "D")}
        gains = {n: sympy.Symbol(f"{n}{i}", real=True) for n in ("Kp", "Ki", "Kd")}
        per.append(SimpleNamespace(**{**vars(S), **names, **gains}))
    # each area, from its block equations with u_k = -C_k ACE_k:
    #   Δf_k = a_k ΔP_dk + b_k ΔP_tie,k   (solved by area_equations, tie power as an input)
    ab = []
    for Si in per:
        C = _pid(Si) if controller is None else sympy.sympify(controller, strict=True)
        eqs, unknowns, inp = area_equations(model, Si)
        eqs = [e.subs(Si.u, -C * (Si.B * unknowns[0] + inp.P_tie)) for e in eqs]
        sol = sympy.solve(eqs, unknowns, dict=True)[0][unknowns[0]]
        ab.append((sympy.cancel(sympy.diff(sol, inp.P_d)),
                   sympy.cancel(sympy.diff(sol, inp.P_tie))))
    # over the area's characteristic polynomial D_k: a_k = na_k/D_k, b_k = nb_k/D_k
    parts = []
    for a, b in ab:
        na, D = sympy.fraction(a)
        nb = sympy.cancel(b * D)
        if sympy.fraction(nb)[1] != 1:  # pragma: no cover - a and b share the denominator
            raise AssertionError("tie-line input and load do not share the area denominator")
        parts.append((sympy.expand(na), sympy.expand(nb), sympy.expand(D)))
    (na1, nb1, D1), (na2, nb2, D2) = parts
    k = 2 * sympy.pi * S.T12  # (6.6): ΔP_tie1 = (k/s)(Δf1 - Δf2), ΔP_tie2 = -ΔP_tie1
    # Δf1 = a1 Pd1 + b1 Pt1, Δf2 = a2 Pd2 - b2 Pt1 eliminated by hand (no gcd of the large
    # multivariate polynomials): common denominator Delta = s D1 D2 - k (nb1 D2 + nb2 D1)
    Delta = sympy.expand(s * D1 * D2 - k * (nb1 * D2 + nb2 * D1))
    tf = {
        "ptie1/Pd1": k * na1 * D2, "df1/Pd1": na1 * (s * D2 - k * nb2),
        "df2/Pd1": -k * nb2 * na1,
        "ptie1/Pd2": -k * na2 * D1, "df2/Pd2": na2 * (s * D1 - k * nb1),
        "df1/Pd2": -k * nb1 * na2,
    }
    out = {"symbols": per, "denominator": Delta}
    for name, num in tf.items():
        out[name] = sympy.expand(num) / Delta
    for j in (1, 2):
        out[f"ace1/Pd{j}"] = sympy.expand(per[0].B * tf[f"df1/Pd{j}"] + tf[f"ptie1/Pd{j}"]) / Delta
        out[f"ace2/Pd{j}"] = sympy.expand(per[1].B * tf[f"df2/Pd{j}"] - tf[f"ptie1/Pd{j}"]) / Delta
    # (6.7): the isolated area (tie line open) seen from u_i to ACE_i
    eqs1, unk1, inp1 = area_equations(model, per[0])
    sol1 = sympy.solve([e.subs(inp1.P_tie, 0) for e in eqs1], unk1, dict=True)[0]
    out["plant1"] = sympy.cancel(per[0].B * sympy.diff(sol1[unk1[0]], inp1.u))
    return out


@verified_by(
    "tests/test_lfc_models.py::test_corrected_6_13_b0_and_6_14_realisation",
    equations=("6.13",),
)
@cache
def generalised_6_13() -> SimpleNamespace:
    """(6.13) derived from the non-reheat plant: ``G = K/(s^3 + b2 s^2 + b1 s + b0)`` (monic
    denominator), with ``sigma = T_G T_T T_P``."""
    S = symbols()
    num, den = sympy.fraction(plant("nonreheat"))
    pden = sympy.Poly(den, S.s)
    lead = pden.LC()
    coeffs = [sympy.factor(c / lead) for c in pden.all_coeffs()]
    K = sympy.factor(sympy.cancel(num / lead))
    b2, b1, b0 = coeffs[1], coeffs[2], coeffs[3]
    G = K / (S.s**3 + b2 * S.s**2 + b1 * S.s + b0)
    return SimpleNamespace(K=K, b0=b0, b1=b1, b2=b2, G=G, sigma=S.T_G * S.T_T * S.T_P)


@verified_by(
    "tests/test_lfc_models.py::test_corrected_6_13_b0_and_6_14_realisation",
    equations=("6.14",),
)
def state_space_6_14(corrected: bool = True):
    """(6.14) in the symbols ``b0 b1 b2 K``: companion form, last row ``-b0 -b1 -b2``
    (``corrected=False``: as printed, ``+b2``).

    Parameters
    ----------
    corrected : bool, optional
        The corrected last row (else the printed one, ERRATA).

    Returns
    -------
    A, B, C : sympy.Matrix

    Examples
    --------
    >>> A, B, C = state_space_6_14()
    >>> A.row(2), state_space_6_14(corrected=False)[0][2, 2]
    (Matrix([[-b0, -b1, -b2]]), b2)
    >>> S = symbols()
    >>> sympy.factor((C * (S.s * sympy.eye(3) - A).inv() * B)[0, 0])
    K/(b0 + b1*s + b2*s**2 + s**3)
    """
    S = symbols()
    last = -S.b2 if corrected else S.b2
    A = sympy.Matrix([[0, 1, 0], [0, 0, 1], [-S.b0, -S.b1, last]])
    B = sympy.Matrix([0, 0, S.K])
    C = sympy.Matrix([[1, 0, 0]])
    return A, B, C


def _tf_of(A, B, C):
    S = symbols()
    n = A.shape[0]
    return sympy.cancel((C * (S.s * sympy.eye(n) - A).inv() * B)[0, 0])


@verified_by(
    "tests/test_derive_crosschecks.py::test_lfc_characteristic_6_15_roots_are_the_feedback_poles",
    equations=("6.13", "6.15"),
)
def characteristic_6_15():
    """Numerator of ``1 + G C`` for ``G`` of (6.13) in ``b0 b1 b2 K`` and the ideal PID,
    monic in s (the loop polynomial (6.15))."""
    S = symbols()
    G = S.K / (S.s**3 + S.b2 * S.s**2 + S.b1 * S.s + S.b0)
    num, _ = sympy.fraction(sympy.cancel(1 + G * _pid(S)))
    p = sympy.Poly(num, S.s)
    return sympy.expand(p.as_expr() / p.LC())


@not_derivation(
    "a transcription of the thesis's printed text (data, not derived); the derivation it is "
    "compared with carries the check"
)
@cache
def printed_equations() -> dict:
    """The printed equations typed from the thesis (K_G = K_T = 1)."""
    S = symbols()
    s = S.s
    sig = S.T_G * S.T_T * S.T_P
    GG, GT, GP = governor(), turbine(False), power_system("KP")
    return {
        "(6.1)": GG * GT * GP / (1 + GG * GT * GP / S.R),
        "(6.2)": S.R * S.K_P / ((S.T_P * S.T_G * S.T_T * s**3
                                + (S.T_P * S.T_G + S.T_P * S.T_T + S.T_G * S.T_T) * s**2
                                + (S.T_P + S.T_G + S.T_T) * s + 1) * S.R + S.K_P),
        "(6.3)": (S.c * S.T_R + 1) / ((S.T_R * s + 1) * (S.T_T * s + 1)),
        "(6.4)": S.R * S.K_P * (S.c * S.T_R + 1)
        / ((S.T_R * s + 1) * (S.T_T * s + 1) * (S.T_G * s + 1) * (S.T_P * s + 1) * S.R
           + S.K_P * (S.c * S.T_R + 1)),
        "(6.13)": {"K": S.K_P / sig, "b0": 1 + S.K_P / (sig * S.R),
                   "b1": (S.T_G + S.T_T + S.T_P) / sig,
                   "b2": (S.T_G * S.T_T + S.T_G * S.T_P + S.T_T * S.T_P) / sig},
        "(6.14)": state_space_6_14(corrected=False),
        "(6.15)": s**4 + S.b2 * s**3 + (S.b1 + S.K * S.Kd) * s**2 + (S.b0 + S.K * S.Kp) * s
        + S.K * S.Ki,
        "(6.33)": S.R / ((2 * S.H * S.T_G * S.T_T * s**3
                          + (2 * S.H * S.T_G + S.D * S.T_G * S.T_T + 2 * S.H * S.T_T) * s**2
                          + (2 * S.H + S.D * S.T_G + S.D * S.T_T) * s) * S.R + S.R * S.D + 1),
    }


def _same(a, b) -> bool:
    return sympy.cancel(sympy.together(a - b)) == 0


@cache
def _compare():
    S = symbols()
    P = printed_equations()
    rows = []

    def row(eq, printed, derived, note):
        rows.append({"equation": eq, "printed": sympy.sstr(printed),
                     "derived": sympy.sstr(derived), "equal": _same(printed, derived)
                     if not isinstance(printed, (dict, tuple)) else None, "note": note,
                     "printed_latex": sympy.latex(printed),
                     "derived_latex": sympy.latex(derived)})
        return rows[-1]

    row("(6.1)", P["(6.1)"], plant("nonreheat"),
        "droop-closed plant solved from the block equations (Fig. 6.3)")
    row("(6.2)", P["(6.2)"], plant("nonreheat"), "non-reheat plant")
    r = row("(6.3)", P["(6.3)"], turbine(True),
            "reheat turbine from HP stage + reheater; printed 'c T_R + 1' lacks the s")
    if not r["equal"]:
        fixed = P["(6.3)"].subs(S.c * S.T_R + 1, S.c * S.T_R * S.s + 1)
        verdict = "equal" if _same(fixed, turbine(True)) else "still different"
        r["note"] += f"; with c T_R s + 1 it is {verdict}"
    r = row("(6.4)", P["(6.4)"], plant("reheat"), "reheat plant")
    if not r["equal"]:
        fixed = P["(6.4)"].subs(S.c * S.T_R + 1, S.c * S.T_R * S.s + 1)
        r["note"] += ("; printed 'c T_R + 1' lacks the s: with c T_R s + 1 it is "
                      + ("equal" if _same(fixed, plant("reheat")) else "still different"))
    tw = two_area()
    p1 = tw["symbols"][0]
    sub = {getattr(p1, n): getattr(S, n) for n in ("K_P", "T_P", "T_G", "T_T", "R", "B")}
    row("(6.7)", S.B * plant("nonreheat"), tw["plant1"].xreplace(sub),
        "each area's plant B_i G with the tie line open (u_i -> ACE_i)")
    # (6.13): coefficient by coefficient
    g = generalised_6_13()
    pr = P["(6.13)"]
    for name in ("K", "b0", "b1", "b2"):
        ok = _same(pr[name], getattr(g, name))
        note = "monic form of (6.2)"
        if not ok:
            note += f"; derived {name} = {plain(sympy.factor(getattr(g, name)))}"
        rows.append({"equation": f"(6.13) {name}", "printed": sympy.sstr(pr[name]),
                     "derived": sympy.sstr(sympy.factor(getattr(g, name))), "equal": ok,
                     "note": note, "printed_latex": sympy.latex(pr[name]),
                     "derived_latex": sympy.latex(sympy.factor(getattr(g, name)))})
    # (6.14): transfer function of the printed and corrected realisations vs (6.13)
    target = S.K / (S.s**3 + S.b2 * S.s**2 + S.b1 * S.s + S.b0)
    Ap, Bp, Cp = P["(6.14)"]
    tf_p = _tf_of(Ap, Bp, Cp)
    Ac, Bc, Cc = state_space_6_14(True)
    ok = _same(tf_p, target)
    rows.append({"equation": "(6.14)", "printed": sympy.sstr(Ap),
                 "derived": sympy.sstr(Ac), "equal": ok, "printed_latex": sympy.latex(Ap),
                 "derived_latex": sympy.latex(Ac),
                 "note": "C (sI - A)^-1 B of the printed A is " + plain(tf_p)
                 + ("" if ok else "; with the last entry -b2 it equals (6.13): "
                    + str(_same(_tf_of(Ac, Bc, Cc), target)))})
    row("(6.15)", P["(6.15)"], characteristic_6_15(), "PID loop polynomial 1 + G C = 0")
    row("(6.33)", P["(6.33)"], plant("newengland"),
        "New England area: G_P = 1/(2 H s + D), droop closed")
    return tuple(rows)


@not_derivation(
    "a comparison tool: derived against printed, decided by an exact zero test; the "
    "derivations it compares carry their checks"
)
def compare_printed() -> list[dict]:
    """Rows ``{equation, printed, derived, equal, note}`` (and ``printed_latex``,
    ``derived_latex``: the same formulas in LaTeX), decided symbolically (exact zero test of
    printed - derived after cancellation; (6.14) through its transfer function)."""
    return [dict(r) for r in _compare()]


# --------------------------------------------------------------------- state-space of the loop
#: Per-area parameter names of the state-space models (area ``i`` suffixed ``i``, 1-based).
AREA_PARAMS = ("K_P", "T_P", "T_G", "T_T", "R", "T_R", "c", "B")
#: Per-area PID parameter names (``F``: 1 for the filtered derivative ``Kd N s/(s + N)``, 0 for
#: the ideal ``Kd s``; only where the layout has a filter state).
PID_PARAMS = ("Kp", "Ki", "Kd", "N", "F")


def _area_symbols(i: int) -> SimpleNamespace:
    """Area ``i``'s (1-based) parameter and PID symbols, suffixed ``i`` as in :func:`two_area`."""
    pos = {n: sympy.Symbol(f"{n}{i}", positive=True) for n in AREA_PARAMS}
    real = {n: sympy.Symbol(f"{n}{i}", real=True) for n in PID_PARAMS}
    return SimpleNamespace(**pos, **real)


def _tie_symbol(i: int, j: int) -> sympy.Symbol:
    """``T_ij`` of (6.6) for the areas ``i < j`` (zero-based), named ``T{i+1}{j+1}``."""
    return sympy.Symbol(f"T{i + 1}{j + 1}", nonnegative=True)


def _area_dynamics(P, x: dict, *, ptie, load, control, valve=None, power=None,
                   describing=None) -> SimpleNamespace:
    """The first-order blocks of one area (Fig. 6.3) as state equations: power system
    ``Δf' = (K_P (ΔP_G - ΔP_d - ΔP_tie) - Δf)/T_P``, governor ``X_G' = (v - X_G)/T_G`` with
    ``v = u - Δf/R``, turbine ``x_T' = (ΔX_G - x_T)/T_T`` (reheat: ``x_R' = (x_T - x_R)/T_R``,
    ``ΔP_T = c x_T + (1 - c) x_R``).  ``x`` maps the state names ``f g t [r]`` to symbols;
    ``control(df_dot) -> u`` closes the controller (it may use ``Δf'``: an ideal derivative);
    ``valve``/``power`` replace the governor output (turbine input) / the generated power by a
    nonlinear block's output; ``describing = (N1, N2, omega0)`` puts ``N1 + (N2/omega0) s``
    in series with the governor.  Returns the rates and the block signals."""
    P_T = P.c * x["t"] + (1 - P.c) * x["r"] if "r" in x else x["t"]
    P_G = P_T if power is None else power
    df_dot = (P.K_P * (P_G - load - ptie) - x["f"]) / P.T_P
    u = control(df_dot)
    v = u - x["f"] / P.R
    g_dot = (v - x["g"]) / P.T_G
    if describing is not None:
        N1, N2, w0 = describing
        kk = N2 / w0
        y_g = kk * g_dot + N1 * x["g"]  # (N1 + kk s) applied to X_G = v/(1 + s T_G)
    else:
        y_g = x["g"]
    G_out = y_g if valve is None else valve
    rates = {"g": g_dot, "t": (G_out - x["t"]) / P.T_T, "f": df_dot}
    if "r" in x:
        rates["r"] = (x["t"] - x["r"]) / P.T_R
    return SimpleNamespace(rates=rates, P_T=P_T, y_g=y_g, u=u, v=v, df_dot=df_dot)


def _tie_rates(df: list, n_areas: int) -> list:
    """``ΔP_tie,i' = 2 pi sum_j T_ij (Δf_i - Δf_j)`` (6.6), every pair ``i < j`` a symbol."""
    out = []
    for i in range(n_areas):
        acc = sympy.Integer(0)
        for j in range(n_areas):
            if i != j:
                acc += 2 * sympy.pi * _tie_symbol(min(i, j), max(i, j)) * (df[i] - df[j])
        out.append(acc)
    return out


def _jacobian(rows, variables) -> sympy.Matrix:
    """The coefficient matrix of linear expressions (exact: every entry constant in them)."""
    if not rows:
        return sympy.zeros(0, len(variables))
    M = sympy.Matrix([[sympy.diff(r, v) for v in variables] for r in rows])
    if any(e.has(*variables) for e in M):  # pragma: no cover - the block equations are linear
        raise AssertionError("the LFC block equations are not linear in the states")
    return M


@verified_by(
    "tests/test_lfc_models.py::test_generated_plant_state_space_equals_hand_assembly",
    "tests/test_lfc_models.py::test_plant_state_space_transfer_functions_equal_symbolic_plants",
    equations=("6.1", "6.3", "6.5", "6.6", "6.33"),
)
@cache
def plant_state_space(reheat: tuple[bool, ...]) -> SimpleNamespace:
    """The open LFC plant of ``len(reheat)`` areas as a state space in the symbols of
    :func:`_area_symbols` (and ``T_ij``), from the block equations of :func:`_area_dynamics`.

    States per area ``f t [r] g [p]`` (``r``: reheat area; ``p`` the tie-line power, two or
    more areas).  Inputs: ``B`` the control ``U_i`` (added to the governor input), ``E`` the
    loads ``ΔP_d,i`` (power-system input).  Outputs ``C``: rows ``ACE_1..m`` ((6.5): ``B_i
    Δf_i + ΔP_tie,i``; one area: ``Δf``), ``Δf_1..m``, ``ΔP_tie,1..m``.  Returns
    ``SimpleNamespace(A, B, E, C, states, outputs, params)`` (``params`` the symbols in the
    order of the generated function's arguments).

    Parameters
    ----------
    reheat : tuple of bool
        One entry per area: whether it has a reheat turbine.

    Examples
    --------
    >>> ss = plant_state_space((False, True))
    >>> ss.states[:4], ss.A.shape, ss.B.shape, ss.outputs[:2]
    (['f1', 't1', 'g1', 'p1'], (9, 9), (9, 2), ['ACE1', 'ACE2'])
    """
    m = len(reheat)
    multi = m > 1
    names, X = [], {}
    for i in range(m):
        for s in ("f", "t") + (("r",) if reheat[i] else ()) + ("g",) + (("p",) if multi else ()):
            X[(i, s)] = sympy.Symbol(f"x_{s}{i + 1}")
            names.append(f"{s}{i + 1}")
    U = [sympy.Symbol(f"U{i + 1}") for i in range(m)]
    L = [sympy.Symbol(f"P_d{i + 1}") for i in range(m)]
    P = [_area_symbols(i + 1) for i in range(m)]
    df = [X[(i, "f")] for i in range(m)]
    ptie = [X[(i, "p")] if multi else sympy.Integer(0) for i in range(m)]
    tie_dot = _tie_rates(df, m) if multi else [0] * m
    rates, ace = {}, []
    for i in range(m):
        x = {s: X[(i, s)] for s in ("f", "t", "r", "g") if (i, s) in X}
        dyn = _area_dynamics(P[i], x, ptie=ptie[i], load=L[i], control=lambda _d, i=i: U[i])
        for s, r in dyn.rates.items():
            rates[(i, s)] = r
        if multi:
            rates[(i, "p")] = tie_dot[i]
        ace.append(P[i].B * df[i] + ptie[i] if multi else df[i])
    states = [X[k] for k in X]
    f = [rates[k] for k in X]
    outputs = ([f"ACE{i + 1}" for i in range(m)] + [f"df{i + 1}" for i in range(m)]
               + [f"ptie{i + 1}" for i in range(m)])
    params = []
    for i in range(m):
        used = ("K_P", "T_P", "T_G", "T_T", "R") + (("T_R", "c") if reheat[i] else ()) + (
            ("B",) if multi else ())
        params += [getattr(P[i], n) for n in used]
    if multi:
        params += [_tie_symbol(i, j) for i in range(m) for j in range(i + 1, m)]
    return SimpleNamespace(
        A=_jacobian(f, states), B=_jacobian(f, U), E=_jacobian(f, L),
        C=_jacobian(ace + df + ptie, states), states=names, outputs=outputs, params=params)


@verified_by(
    "tests/test_lfc_models.py::test_loop_state_space_load_path_equals_symbolic",
    "tests/test_lfc_models.py::test_generated_loop_matrices_equal_hand_assembly",
    "tests/test_lfc_models.py::test_linear_run_equals_forced_response_of_load_path",
    "tests/test_lfc_models.py::test_two_area_simulation_equals_symbolic_closed_loop",
    equations=("6.1", "6.3", "6.5", "6.6", "6.33"),
)
@cache
def loop_state_space(area_states: tuple[tuple[str, ...], ...],
                     blocks: tuple[tuple[int, str], ...], multi: bool,
                     describing: bool = False, grc_governor: bool = False) -> SimpleNamespace:
    """The LFC loop between its nonlinear blocks as linear maps of ``z = (x, w)``.

    Layout (the caller's, :class:`numeric.lfc._Structure`): ``area_states`` names each area's
    states in order, numbered consecutively over the areas -- ``g t r f p z d``: governor,
    turbine, reheater (a reheat area), frequency, tie power (``multi``), PID integral,
    derivative filter (a filtered area); inputs ``w = (outputs of the nonlinear blocks,
    constant 1, loads ΔP_d,i)`` with ``blocks`` the ``(area, kind)`` in evaluation order, kind
    ``"grc_rl"`` (literal rate limiter), ``"backlash"`` or ``"grc_aw"`` (limited integrator).

    The plant of :func:`_area_dynamics`, the tie lines (6.6), each area's
    PID on ``e_i = -ACE_i`` (6.5) (single area ``e = -Δf``; ideal derivative ``Kd e'`` or,
    where ``filt``, ``F Kd N (e - N x_d) + (1 - F) Kd e'`` with ``x_d' = F (e - N x_d)``).

    A backlash block's output replaces the governor output at the turbine input; a literal
    rate limiter (``grc_rl``) the generated power (``grc_governor``: the valve position, before
    the backlash); ``grc_aw`` records the limited stage's rate.  ``describing``: the GDB's
    describing function ``N1 + (N2/omega0) s`` in series with each governor.

    Returns ``SimpleNamespace(M, params)``: ``M`` maps ``"A" [n, n]``, ``"Bw" [n, nw]``,
    ``"Q"``/``"Qd"`` ``[nq, n + nw]`` (each block's input and, for a backlash, its input's rate;
    zero rows where none), ``"df" "ptie" "ace" "u" "e"`` ``[areas, n + nw]`` and the turbine
    rows with the backlash engaged upwards/downwards ``"up" "down"`` ``[areas, n + nw]``
    (``y_g -+ width/2`` drives the turbine) to SymPy matrices; ``params`` the argument symbols
    (per area ``AREA_PARAMS`` + ``PID_PARAMS``, the ties ``T_ij``, ``N1 N2 omega0 width``).

    Parameters
    ----------
    area_states : tuple of tuple of str
        Each area's state letters, in order (``g t r f p z d``).
    blocks : tuple of (int, str)
        The nonlinear blocks ``(area, kind)`` in evaluation order.
    multi : bool
        Whether the areas are joined by tie lines (two or more areas).
    describing : bool, optional
        Put the GDB's describing function in series with each governor.
    grc_governor : bool, optional
        A literal rate limiter limits the valve position (else the generated power).

    Examples
    --------
    One non-reheat area with a PID and no nonlinear block:

    >>> loop = loop_state_space((("g", "t", "f", "z"),), (), False)
    >>> loop.M["A"].shape, loop.params[:3]
    ((4, 4), [K_P1, T_P1, T_G1])
    """
    n_areas = len(area_states)
    st, k = [], 0
    for names in area_states:
        st.append({nm: k + j for j, nm in enumerate(names)})
        k += len(names)
    nq = len(blocks)
    lay = SimpleNamespace(st=st, n=k, nq=nq, one=nq, load0=nq + 1, nw=nq + 1 + n_areas,
                          bidx={b: j for j, b in enumerate(blocks)})
    n, nw = lay.n, lay.nw
    xs = sympy.symbols(f"x0:{n}")
    ws = sympy.symbols(f"w0:{nw}")
    zs = list(xs) + list(ws)
    P = [_area_symbols(i + 1) for i in range(n_areas)]
    N1, N2, w0, width = sympy.symbols("gdb_N1 gdb_N2 gdb_omega0 gdb_width", real=True)
    one = ws[lay.one]
    df = [xs[lay.st[i]["f"]] for i in range(n_areas)]
    ptie = [xs[lay.st[i]["p"]] if multi else sympy.Integer(0) for i in range(n_areas)]
    tie_dot = _tie_rates(df, n_areas) if multi else [sympy.Integer(0)] * n_areas
    rates = {}
    Q = [sympy.Integer(0)] * lay.nq
    Qd = [sympy.Integer(0)] * lay.nq
    out = {k: [] for k in ("df", "ptie", "ace", "u", "e", "up", "down")}
    for i in range(n_areas):
        st, p = lay.st[i], P[i]
        x = {s: xs[st[s]] for s in ("g", "t", "r", "f") if s in st}
        rl = lay.bidx.get((i, "grc_rl"))
        bl = lay.bidx.get((i, "backlash"))
        aw = lay.bidx.get((i, "grc_aw"))
        sig = {}

        def control(df_dot, i=i, st=st, p=p, sig=sig):
            ace = p.B * df[i] + ptie[i] if multi else df[i]
            ace_dot = p.B * df_dot + tie_dot[i] if multi else df_dot
            e, e_dot = -ace, -ace_dot
            u = p.Kp * e + p.Ki * xs[st["z"]]
            if "d" in st:
                xd = xs[st["d"]]
                u += p.F * p.Kd * p.N * (e - p.N * xd) + (1 - p.F) * p.Kd * e_dot
                sig["d"] = p.F * (e - p.N * xd)
            else:
                u += p.Kd * e_dot
            sig.update(ace=ace, e=e, u=u)
            return u

        power = ws[rl] if rl is not None and not grc_governor else None
        valve = ws[bl] if bl is not None else None
        if rl is not None and grc_governor:  # limiter on the valve position, before the GDB
            valve = ws[rl] if bl is None else valve
        dyn = _area_dynamics(p, x, ptie=ptie[i], load=ws[lay.load0 + i], control=control,
                             valve=valve, power=power,
                             describing=(N1, N2, w0) if describing else None)
        rates.update({st[s]: r for s, r in dyn.rates.items()})
        rates[st["z"]] = sig["e"]
        if "d" in st:
            rates[st["d"]] = sig["d"]
        if multi:
            rates[st["p"]] = tie_dot[i]
        y_g = dyn.y_g
        if rl is not None:
            Q[rl] = y_g if grc_governor else dyn.P_T
            if grc_governor:
                y_g = ws[rl]
        if bl is not None:
            Q[bl] = y_g
            Qd[bl] = sympy.Integer(0) if (rl is not None and grc_governor) else dyn.rates["g"]
            h = width / 2
            out["up"].append((y_g - h * one - x["t"]) / p.T_T)
            out["down"].append((y_g + h * one - x["t"]) / p.T_T)
        else:
            out["up"].append(sympy.Integer(0))
            out["down"].append(sympy.Integer(0))
        if aw is not None:
            Q[aw] = dyn.rates["g"] if grc_governor else dyn.rates["t"]
        for k in ("ace", "u", "e"):
            out[k].append(sig[k])
        out["df"].append(df[i])
        out["ptie"].append(ptie[i])
    f = [rates[k] for k in range(n)]
    M = {"A": _jacobian(f, xs), "Bw": _jacobian(f, ws), "Q": _jacobian(Q, zs),
         "Qd": _jacobian(Qd, zs)}
    M.update({k: _jacobian(v, zs) for k, v in out.items()})
    params = [getattr(p, nm) for p in P for nm in AREA_PARAMS + PID_PARAMS]
    params += [_tie_symbol(i, j) for i in range(n_areas) for j in range(i + 1, n_areas)]
    params += [N1, N2, w0, width]
    return SimpleNamespace(M=M, params=params)
