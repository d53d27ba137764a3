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
    """``G_G = 1/(1 + s T_G)``."""
    S = S or symbols()
    return 1 / (1 + S.s * S.T_G)


@verified_by(
    "tests/test_derive_crosschecks.py::test_lfc_blocks_against_python_control",
    equations=("6.3",),
)
def turbine(reheat: bool = False, S=None):
    """Non-reheat ``1/(1 + s T_T)``; reheat: HP fraction ``c`` direct, ``1 - c`` through the
    reheater ``1/(1 + s T_R)`` (the physical model behind (6.3)), cancelled to one fraction."""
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
    """``K_P/(1 + s T_P)`` (``kind="KP"``) or ``1/(2 H s + D)`` (``"inertia"``, (6.33))."""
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
    ``(equations, unknowns, inputs)``."""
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
    """``G_G G_T G_P`` (droop not closed), cancelled."""
    GG, GT, GP = _blocks(model)
    return sympy.cancel(GG * GT * GP)


@verified_by(
    "tests/test_lfc_models.py::test_symbolic_plants_equal_python_control_reductions",
    equations=("6.1", "6.2", "6.3", "6.4", "6.33"),
)
@cache
def plant(model: str):
    """``Δf/u`` with the droop closed (6.1), solved from the block equations (no load, no tie)."""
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
    """``Δf/ΔP_d`` with ``u = -C Δf`` (default the ideal PID), solved from the block equations."""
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
    polynomials is slow; equal as rational functions)."""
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
    (``corrected=False``: as printed, ``+b2``)."""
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
