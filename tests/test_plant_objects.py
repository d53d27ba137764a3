"""Every public plant-taking function gives the same result for every plant form (issue 12,
item 5): ``(num, den)`` lists, a ``(num, den)`` pair, strings for the safe parser, a
python-control ``TransferFunction``, a ``derive.parse.Plant``, a plant file
(:class:`numeric.plant.PlantFile`) and a python-control ``StateSpace``; all go through
:func:`numeric.plant_input.as_num_den`.

Tolerances.  The lists, pair, strings, transfer function, ``Plant`` and plant file of a plant
with dyadic coefficients are the *same* float arrays after the conversion, so their results
are compared for equality (``EXACT``: no tolerance).  A ``StateSpace`` is converted back through
``det(sI - A)`` from its eigenvalues, which changes each coefficient by rounding only: the
coefficients agree to ``SS_COEFF = 1e-12`` relative to the largest one (asserted first), and
the results of well-conditioned computations on them to ``SS_RESULT = 1e-9`` relative (the
1000-fold margin covers the conditioning of a root, a margin or a boundary point on these test
plants; the measured differences are 1e-15..1e-13).  The one exception is the frequency of the
sensitivity peak, an argmax: a maximum is flat (``f(w* + d) - f(w*) ~ d^2``), so the optimiser
fixes it only to about ``sqrt(eps)`` relative (measured 8e-9): ``ARGMAX = 1e-6``.  Exact
verdicts (the Routh test) agree exactly away from the boundary.

Bad plants (a MIMO ``StateSpace``, an improper or discrete-time ``TransferFunction``) are one
line of :class:`InputError` from every function.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
import sympy
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from derive.adaptive import law
from derive.errors import InputError
from derive.parse import parse_plant
from derive.routh import critical_values, hurwitz_intervals, routh_analysis
from numeric import indices, kharitonov, lqg, lqr, margins, qrawcp, sbl, simulate
from numeric.infer_weights import design_with_rule
from numeric.plant import from_mapping
from numeric.plant_input import as_num_den

SS_COEFF = 1e-12
SS_RESULT = 1e-9
ARGMAX = 1e-6

#: Two plants with dyadic coefficients: the thesis's Example 3 ``1/(s+1)^4`` (all-pole) and one
#: with a zero, ``(0.5 s + 2)/(s^3 + 3 s^2 + 4 s + 2)``; each also as a plant file whose
#: parameters (one of them uncertain) give these coefficients at nominal.
PLANTS = {
    "allpole": dict(num=[1.0], den=[1.0, 4.0, 6.0, 4.0, 1.0],
                    text=("1", "(s+1)^4"),
                    file={"name": "ex3", "plant": {"num": "k", "den": "(s + 1)^4 + (a - 4)*s^3"},
                          "parameters": {"k": 1.0,
                                         "a": {"nominal": 4.0, "interval": [3.5, 4.5]}}}),
    "zero": dict(num=[0.5, 2.0], den=[1.0, 3.0, 4.0, 2.0],
                 text=("0.5*s + 2", "s^3 + 3*s^2 + 4*s + 2"),
                 file={"name": "zero", "plant": {"num": "c*s + 2", "den": "s^3 + 3*s^2 + 4*s + 2"},
                       "parameters": {"c": {"nominal": 0.5, "interval": [0.25, 0.75]}}}),
}
EXACT_FORMS = ("pair", "strings", "tf", "Plant", "plant file")


def form(name: str, key: str):
    """Plant ``key`` as the one object of form ``name`` (``den`` left out)."""
    p = PLANTS[key]
    if name == "pair":
        return (list(p["num"]), list(p["den"]))
    if name == "strings":
        return p["text"]
    if name == "tf":
        return control.tf(p["num"], p["den"])
    if name == "ss":
        return control.ss(control.tf(p["num"], p["den"]))
    if name == "Plant":
        return parse_plant(*p["text"])
    if name == "plant file":
        return from_mapping(p["file"], f"<{key}>")
    raise AssertionError(name)


def same(a, b, ss: bool) -> None:
    """``a == b`` (nested dicts, lists, arrays, numbers); within :data:`SS_RESULT` for a
    state-space input."""
    if isinstance(a, dict):
        assert set(a) == set(b)
        for k in a:
            if ss and k == "w_sensitivity_peak":  # an argmax (module docstring)
                np.testing.assert_allclose(a[k], b[k], rtol=ARGMAX)
            else:
                same(a[k], b[k], ss)
        return
    if isinstance(a, (bool, str, type(None))) or isinstance(b, (bool, str, type(None))):
        assert a == b
        return
    if isinstance(a, (list, tuple)) and any(
            isinstance(x, (list, tuple, dict, np.ndarray)) for x in a):
        assert isinstance(b, (list, tuple)) and len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            same(x, y, ss)
        return
    a_, b_ = np.asarray(a), np.asarray(b)
    assert a_.shape == b_.shape
    if ss:
        fin = np.abs(b_[np.isfinite(b_)]) if np.issubdtype(b_.dtype, np.number) else []
        scale = max(float(np.max(fin, initial=0.0)), 1e-300)  # infinities must match as such
        np.testing.assert_allclose(a_, b_, rtol=SS_RESULT, atol=SS_RESULT * scale)
    else:
        np.testing.assert_array_equal(a_, b_)


@pytest.mark.parametrize("key", list(PLANTS))
def test_conversion_is_exact_and_state_space_rounding_is_small(key):
    p = PLANTS[key]
    for name in EXACT_FORMS:
        num, den = as_num_den(form(name, key))
        np.testing.assert_array_equal(num, p["num"])
        np.testing.assert_array_equal(den, p["den"])
    num, den = as_num_den(form("ss", key), monic=True)
    assert num.size == len(p["num"]) and den.size == len(p["den"])
    scale = max(np.max(np.abs(p["den"])), np.max(np.abs(p["num"])))
    np.testing.assert_allclose(den, p["den"], rtol=0, atol=SS_COEFF * scale)
    np.testing.assert_allclose(num, p["num"], rtol=0, atol=SS_COEFF * scale)


# --------------------------------------------------------------------------------------------
# every function: (num, den) positional is the reference, every other form must agree

KD = 0.25
KP, KI = np.array([0.3, 1.0, 2.5]), np.array([0.2, 0.4, 3.0])
W = np.linspace(0.0, 3.0, 31)
T = np.linspace(0.0, 8.0, 401)
PIDS = simulate.PID(1.0, 0.5, 0.2, N=20.0)


def _region(r):
    w_close = r.w_close if hasattr(r, "w_close") else r.boundaries[0]["w_close"]
    return {"kp_intervals": [list(x) for x in r.kp_intervals], "bounded": r.bounded,
            "areas": sorted(r.ring_areas), "w_close": w_close, "stable": r.stable}


def _lqr(res):
    return {"K": res.K, "P": res.P}


# name -> (reference call with num, den; the same call with one plant object)
CALLS = {
    "sbl.stable_region": (
        lambda n, d: _region(sbl.stable_region(n, d, KD, resolution=40)),
        lambda g: _region(sbl.stable_region(g, kd=KD, resolution=40))),
    "sbl.common_stable_region": (
        lambda n, d: _region(sbl.common_stable_region([(n, d)], KD, resolution=40)),
        lambda g: _region(sbl.common_stable_region([g], KD, resolution=40))),
    "sbl.boundary": (
        lambda n, d: sbl.boundary(n, d, KD, W), lambda g: sbl.boundary(g, kd=KD, w=W)),
    "sbl.closing_frequency": (
        lambda n, d: sbl.closing_frequency(n, d, KD), lambda g: sbl.closing_frequency(g, kd=KD)),
    "sbl.frequency_grid": (
        lambda n, d: sbl.frequency_grid(n, d, KD), lambda g: sbl.frequency_grid(g, kd=KD)),
    "sbl.characteristic": (
        lambda n, d: sbl.characteristic(n, d, KP, KI, KD),
        lambda g: sbl.characteristic(g, kp=KP, ki=KI, kd=KD)),
    "sbl.rhp_count": (
        lambda n, d: sbl.rhp_count(n, d, KP, KI, KD),
        lambda g: sbl.rhp_count(g, kp=KP, ki=KI, kd=KD)),
    "sbl.spectral_abscissa": (
        lambda n, d: sbl.spectral_abscissa(n, d, KP, KI, KD),
        lambda g: sbl.spectral_abscissa(g, kp=KP, ki=KI, kd=KD)),
    "sbl.closed_loop_point": (
        lambda n, d: {k: np.sort_complex(v) if k == "roots" else v
                      for k, v in sbl.closed_loop_point(n, d, 1.0, 0.4, KD).items()},
        lambda g: {k: np.sort_complex(v) if k == "roots" else v
                   for k, v in sbl.closed_loop_point(g, kp=1.0, ki=0.4, kd=KD).items()}),
    "sbl.is_stabilising": (
        lambda n, d: [sbl.is_stabilising(n, d, a, b, KD) for a, b in zip(KP, KI, strict=True)],
        lambda g: [sbl.is_stabilising(g, kp=a, ki=b, kd=KD) for a, b in zip(KP, KI, strict=True)]),
    "sbl.plant_arrays": (lambda n, d: sbl.plant_arrays(n, d), lambda g: sbl.plant_arrays(g)),
    "qrawcp.design": (
        lambda n, d: {k: getattr(qrawcp.design(n, d), k) for k in ("Kp", "Ki", "Kd", "lam")},
        lambda g: {k: getattr(qrawcp.design(g), k) for k in ("Kp", "Ki", "Kd", "lam")}),
    "infer_weights.design_with_rule": (
        lambda n, d: design_with_rule(n, d, None, lam_rule="s3").Kp,
        lambda g: design_with_rule(g, None, None, lam_rule="s3").Kp),
    "simulate.simulate": (
        lambda n, d: simulate.simulate((n, d), PIDS, T).y,
        lambda g: simulate.simulate(g, PIDS, T).y),
    "simulate.simulate(list)": (
        lambda n, d: simulate.simulate([(n, d), (n, d)], PIDS, T).y,
        lambda g: simulate.simulate([g, g], PIDS, T).y),
    "simulate.closed_loop_tf": (
        lambda n, d: [(t.num[0][0], t.den[0][0]) for t in simulate.closed_loop_tf(n, d, PIDS)],
        lambda g: [(t.num[0][0], t.den[0][0]) for t in simulate.closed_loop_tf(g, pid=PIDS)]),
    "simulate.plant_realisation": (
        lambda n, d: simulate.plant_realisation(n, d), lambda g: simulate.plant_realisation(g)),
    "margins.pid_loop": (
        lambda n, d: margins.pid_loop(n, d, 1.0, 0.5, 0.2),
        lambda g: margins.pid_loop(g, Kp=1.0, Ki=0.5, Kd=0.2)),
    "margins.loop_robustness": (
        lambda n, d: margins.loop_robustness(*margins.pid_loop(n, d, 1.0, 0.5, 0.2)),
        lambda g: margins.loop_robustness(
            control.tf(*margins.pid_loop(g, Kp=1.0, Ki=0.5, Kd=0.2)))),
    "margins.sensitivity_peak": (
        lambda n, d: dict(zip(("peak", "w_sensitivity_peak"),
                              margins.sensitivity_peak(*margins.pid_loop(n, d, 1.0, 0.5)),
                              strict=True)),
        lambda g: dict(zip(("peak", "w_sensitivity_peak"), margins.sensitivity_peak(
            control.tf(*margins.pid_loop(g, Kp=1.0, Ki=0.5))), strict=True))),
    "indices.step_error_indices": (
        lambda n, d: indices.step_error_indices(*margins.pid_loop(n, d, 1.0, 0.5, 0.2)),
        lambda g: indices.step_error_indices(
            control.tf(*margins.pid_loop(g, Kp=1.0, Ki=0.5, Kd=0.2)))),
    "lqr.canonical_form": (lambda n, d: lqr.canonical_form(d), lambda g: lqr.canonical_form(g)),
    "lqr.lqr": (
        lambda n, d: _lqr(lqr.lqr(*lqr.canonical_form(d), np.eye(len(d) - 1), [[2.0]])),
        lambda g, order=4: _lqr(lqr.lqr(g, np.eye(order), [[2.0]]))),
    "kharitonov.loop_intervals": (
        lambda n, d: kharitonov.loop_intervals((n, d), 1.0, 0.5, 0.2),
        lambda g: kharitonov.loop_intervals(g, 1.0, 0.5, 0.2)),
}


#: (form, call) pairs that do not apply, and why.
NOT_APPLICABLE = {
    ("plant file", "kharitonov.loop_intervals"):
        "a plant file is an interval plant there: test_plant_file_interval_plant",
    ("pair", "lqr.canonical_form"): "a list there is a denominator",
    ("strings", "lqr.canonical_form"): "a list there is a denominator",
    ("pair", "lqr.lqr"): "a list there is the matrix A",
    ("strings", "lqr.lqr"): "a list there is the matrix A",
    ("ss", "lqr.lqr"): "a StateSpace is lqr's own (A, B), not the canonical form",
}


@pytest.mark.parametrize("key", list(PLANTS))
@pytest.mark.parametrize("call", list(CALLS))
@pytest.mark.parametrize("name", EXACT_FORMS + ("ss",))
def test_every_form_gives_the_same_result(name, call, key):
    if (name, call) in NOT_APPLICABLE:
        pytest.skip(NOT_APPLICABLE[name, call])
    ref_call, obj_call = CALLS[call]
    p = PLANTS[key]
    ref = ref_call(list(p["num"]), list(p["den"]))
    g = form(name, key)
    got = obj_call(g, len(p["den"]) - 1) if call == "lqr.lqr" else obj_call(g)
    same(got, ref, name == "ss")
    if name == "strings" and not call.startswith("lqr."):
        # the strings as separate positional num, den
        same(ref_call(*p["text"]), ref, False)


def test_the_reference_itself_is_right():
    """The reference calls are not vacuous: Example 3's known SBL range (Kp in (-1, 4) at
    Kd = 0, the (2.30)-(2.31) boundary closing at w = 1) and its exact verdicts."""
    r = sbl.stable_region([1.0], [1.0, 4.0, 6.0, 4.0, 1.0], 0.0, resolution=40)
    assert [list(x) for x in r.kp_intervals] == [[-1.0, 4.0]]
    assert sbl.closing_frequency(control.tf([1.0], [1.0, 4.0, 6.0, 4.0, 1.0])) == pytest.approx(
        1.0, rel=1e-12)
    G = control.tf([1.0], [1.0, 4.0, 6.0, 4.0, 1.0])
    assert sbl.is_stabilising(G, kp=0.35, ki=0.3) and not sbl.is_stabilising(G, kp=0.35, ki=1.1)


def test_loop_objects_from_a_design():
    """The loop as a python-control object from QrawcpResult.loop_tf() is a loop for the
    margins and indices (the same numbers as its (num, den) lists)."""
    res = qrawcp.design(control.tf([1.0], [1.0, 4.0, 6.0, 4.0, 1.0]))
    L = res.loop_tf()
    n, d = L.num[0][0], L.den[0][0]
    assert margins.loop_robustness(L) == margins.loop_robustness(n, d)
    assert indices.step_error_indices(L) == indices.step_error_indices(n, d)
    assert simulate.closed_loop_tf(res.plant_tf(), pid=simulate.PID(res.Kp, res.Ki, res.Kd))[
        0].den[0][0].tolist() == pytest.approx(res.achieved_poly, rel=1e-12)


def test_lqr_of_a_plant_is_the_canonical_form_lqr():
    """lqr(plant, Q, R) is lqr on the canonical form (3.12) of its denominator, B = e_n: the
    gain QRAWCP's design uses (its lqr_gain), for every plant form."""
    res = qrawcp.design([1.0], [1.0, 4.0, 6.0, 4.0, 1.0], q=[1.0, 2.0, 3.0, 4.0], r=0.5)
    for name in ("tf", "Plant", "plant file"):
        K = lqr.lqr(form(name, "allpole"), np.diag([1.0, 2.0, 3.0, 4.0]), [[0.5]]).K
        np.testing.assert_allclose(K[0], res.lqr_gain, rtol=1e-12)
    with pytest.raises(InputError, match="only Q and R"):
        lqr.lqr(form("tf", "allpole"), np.eye(4), [[1.0]], [[1.0]])


def test_lqg_of_a_plant():
    """lqg(plant, Q, R, W, V) equals lqg on its canonical realisation (all-pole plants), and a
    StateSpace gives its own A, B, C."""
    num, den = [3.0], [1.0, 4.0, 8.0]
    A, B, C = lqg.canonical_realisation(num, den)
    ref = lqg.lqg(A, B, C, np.eye(2), [[1.0]], [[1.0]], [[0.5]])
    for obj in (control.tf(num, den), parse_plant("3", "s^2 + 4*s + 8")):
        got = lqg.lqg(obj, np.eye(2), [[1.0]], [[1.0]], [[0.5]])
        np.testing.assert_array_equal(got.K, ref.K)
        np.testing.assert_array_equal(got.L, ref.L)
        np.testing.assert_array_equal(lqg.canonical_realisation(obj)[2], C)
    got = lqg.lqg(control.ss(A, B, C, 0), np.eye(2), [[1.0]], [[1.0]], [[0.5]])
    np.testing.assert_array_equal(got.K, ref.K)
    with pytest.raises(InputError, match="D = 0"):
        lqg.lqg(control.ss(A, B, C, 1.0), np.eye(2), [[1.0]], [[1.0]], [[0.5]])
    with pytest.raises(InputError, match="all-pole"):
        lqg.lqg(control.tf([1.0, 1.0], den), np.eye(2), [[1.0]], [[1.0]], [[0.5]])
    with pytest.raises(InputError, match="needs A, B, C"):
        lqg.lqg(control.tf(num, den), np.eye(2), [[1.0]], [[1.0]])


def test_plant_file_interval_plant():
    """A plant file is an interval plant for loop_intervals: each coefficient's exact range
    over the box.  The enclosure holds every sampled member's loop coefficients and is reached
    (to 1e-12) at the box's ends, the coefficients being affine in the parameter."""
    pf = form("plant file", "allpole")  # a in [3.5, 4.5] on the s^3 coefficient
    ip = kharitonov.IntervalPlant.coerce(pf, "plant")
    assert ip.den_lower == (1.0, 4.0, 6.0, 3.5, 1.0) and ip.den_upper == (1.0, 4.0, 6.0, 4.5, 1.0)
    lo, up = kharitonov.loop_intervals(pf, 1.0, 0.5, 0.2)
    for a in np.linspace(3.5, 4.5, 11):
        c = kharitonov.loop_intervals(([1.0], [1.0, a, 6.0, 4.0, 1.0]), 1.0, 0.5, 0.2)[0]
        assert np.all(lo <= c) and np.all(c <= up)
    ends = [kharitonov.loop_intervals(([1.0], [1.0, a, 6.0, 4.0, 1.0]), 1.0, 0.5, 0.2)[0]
            for a in (3.5, 4.5)]
    np.testing.assert_allclose(np.minimum(*ends), lo, rtol=1e-12)
    np.testing.assert_allclose(np.maximum(*ends), up, rtol=1e-12)
    # a point plant: zero-width intervals equal to the loop polynomial (constant term first)
    lo, up = kharitonov.loop_intervals(control.tf([1.0], [1.0, 4.0, 6.0, 4.0, 1.0]), 1.0, 0.5,
                                       0.2)
    assert lo.tolist() == up.tolist() == [0.5, 2.0, 4.0 + 0.2, 6.0, 4.0, 1.0]


# --------------------------------------------------------------------------------------------
# derive: strings and plant objects (SymPy only)

def test_adaptive_law_forms():
    """law() of lists, strings, a Plant, the plant file's expressions and the plant file: one
    law (the plant file's in its parameters; at nominal it is the numeric one)."""
    ref = law([0.5, 2], [1, 3, 4, 2])
    assert law("0.5*s + 2", "s^3 + 3*s^2 + 4*s + 2").gradient == ref.gradient
    assert law(parse_plant("0.5*s + 2", "s^3 + 3*s^2 + 4*s + 2")).gradient == ref.gradient
    pf = form("plant file", "zero")
    c = pf.expressions.symbol("c")
    for obj in (pf, pf.expressions):
        lw = law(obj)
        assert c in lw.gradient.free_symbols
        assert sympy.simplify(lw.gradient.subs(c, sympy.Rational(1, 2)) - ref.gradient) == 0
    with pytest.raises(InputError, match="python-control system is numeric") as exc:
        law(control.tf([1.0], [1.0, 1.0]))
    assert "\n" not in str(exc.value)


def test_routh_forms():
    """routh_analysis of text, of the expression, and of a plant with its PID (the loop
    polynomial (3.19)), for a gain and for a plant-file parameter."""
    s, K = sympy.symbols("s K")
    ref = routh_analysis(s**3 + 3 * s**2 + 2 * s + K, K)
    got = routh_analysis("s^3 + 3*s^2 + 2*s + K", "K")
    assert got.stable_intervals == ref.stable_intervals == [(0, 6)]
    assert got.critical_values == ref.critical_values
    assert hurwitz_intervals("s^3 + 3*s^2 + 2*s + K", "K") == [(0, 6)]
    assert critical_values("s^3 + 3*s^2 + 2*s + K", "K") == [6]
    # the plant 1/((s+1)(s+2)) under the integrator Ki/s: loop s^3 + 3 s^2 + 2 s + Ki
    G = parse_plant("1", "(s+1)*(s+2)")
    assert routh_analysis(G, "Ki", pid=(0, "Ki", 0)).stable_intervals == [(0, 6)]
    # a plant-file parameter with the designed PID: the bounds pidkit plant analyse reports
    from numeric.plant_analysis import analyse

    pf = from_mapping({"name": "ex3", "plant": {"num": "1", "den": "(s + 1)^4 + (a - 4)*s^3"},
                       "parameters": {"a": {"nominal": 4.0, "interval": [3.5, 4.5]}},
                       "analysis": {"bounds": ["a"]}}, "<ex3>")
    res = qrawcp.design(pf)
    ra = routh_analysis(pf, "a", pid=(res.Kp, res.Ki, res.Kd))
    bounds = analyse(pf).to_json()["bounds"]["a"]
    assert bounds["stable_intervals_exact"] == [[None if v is None else str(v) for v in iv]
                                                for iv in ra.stable_intervals]
    assert ra.stable_intervals  # the designed loop is stable for some a
    with pytest.raises(InputError, match="needs pid"):
        routh_analysis(G, "Ki")
    with pytest.raises(InputError, match="not the parameter"):
        routh_analysis(G, "Ki", pid=("Kp", 0, 0))
    with pytest.raises(InputError, match="is for a plant object"):
        routh_analysis("s^2 + K", "K", pid=(1, 1, 0))
    with pytest.raises(InputError, match="python-control system is numeric"):
        routh_analysis(control.tf([1.0], [1.0, 1.0]), "Kp", pid=("Kp", 0, 0))


# --------------------------------------------------------------------------------------------
# bad plants: one InputError line from every function

MIMO = control.ss(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2)))
IMPROPER = control.tf([1.0, 2.0, 3.0], [1.0, 1.0])
DISCRETE = control.tf([1.0], [1.0, -0.5], 0.1)


@pytest.mark.parametrize("call", list(CALLS))
@pytest.mark.parametrize("bad, message", [(MIMO, "SISO"), (IMPROPER, "improper"),
                                           (DISCRETE, "continuous-time")])
def test_bad_plants_are_one_line_input_errors(call, bad, message):
    if call == "lqr.lqr" and bad is MIMO:
        message = "Q must be 2x2"  # a StateSpace is lqr's own (A, B): MIMO is legal there
    with pytest.raises(InputError, match=message) as exc:
        CALLS[call][1](bad)
    assert "\n" not in str(exc.value)


def test_plant_object_and_den_or_missing_gains():
    G = control.tf([1.0], [1.0, 4.0, 6.0, 4.0, 1.0])
    with pytest.raises(InputError, match="not both"):
        sbl.is_stabilising(G, 0.35, 0.3)  # the gains after a plant object go by keyword
    with pytest.raises(InputError, match="needs the gains kp and ki"):
        sbl.is_stabilising(G, kp=0.35)
    with pytest.raises(InputError, match="needs a PID"):
        simulate.closed_loop_tf(G)
    with pytest.raises(InputError, match="needs Kp"):
        margins.pid_loop(G)
    with pytest.raises(InputError, match="plants must be a list"):
        sbl.common_stable_region(G)


# --------------------------------------------------------------------------------------------
# property: random stable plants, every form the same stable region and verdicts

@st.composite
def stable_plants(draw):
    """A stable plant with real or complex poles and at most n - 1 zeros, rounded to dyadic
    coefficients (so that the strings and the plant objects are the same floats)."""
    n = draw(st.integers(2, 5))
    poles = []
    while len(poles) < n:
        re = -draw(st.floats(0.2, 5.0))
        if len(poles) <= n - 2 and draw(st.booleans()):
            im = draw(st.floats(0.1, 4.0))
            poles += [complex(re, im), complex(re, -im)]
        else:
            poles.append(re)
    m = draw(st.integers(0, n - 1))
    zeros = [draw(st.floats(-5.0, 5.0)) for _ in range(m)]
    k = draw(st.floats(0.25, 8.0))

    def dyadic(c):
        return [float(np.round(x * 2**12) / 2**12) for x in np.real(c)]

    num = dyadic(k * np.poly(zeros)) if m else [float(np.round(k * 2**12) / 2**12)]
    den = dyadic(np.poly(poles))
    assume(num[-1] != 0.0 and np.all(np.roots(den).real < 0))
    return num, den


@settings(max_examples=25, deadline=None)
@given(plant=stable_plants(), kd=st.sampled_from([0.0, 0.1]),
       pts=st.lists(st.tuples(st.floats(-3.0, 6.0), st.floats(-1.0, 6.0)), min_size=1,
                    max_size=6))
def test_random_stable_plants_agree_across_forms(plant, kd, pts):
    """stable_region and is_stabilising: the lists, the transfer function, the Plant and the
    pair give identical regions and verdicts; the StateSpace the same verdict wherever the
    point is not within rounding of the boundary (|spectral abscissa| above 1e-4) and a region
    whose stabilising Kp range agrees to SS_RESULT."""
    num, den = plant
    ref = sbl.stable_region(num, den, kd, resolution=24)
    objs = [(num, den), control.tf(num, den),
            parse_plant(" ".join(repr(c) for c in num), " ".join(repr(c) for c in den))]
    for g in objs:
        same(_region(sbl.stable_region(g, kd=kd, resolution=24)), _region(ref), False)
        for kp, ki in pts:
            assert sbl.is_stabilising(g, kp=kp, ki=ki, kd=kd) == sbl.is_stabilising(
                num, den, kp, ki, kd) == bool(ref.contains(kp, ki))
    ss = control.ss(control.tf(num, den))
    for kp, ki in pts:  # away from the boundary: 1e-4 covers a triple root's rounding shift
        if abs(float(sbl.spectral_abscissa(num, den, kp, ki, kd))) > 1e-4:
            assert sbl.is_stabilising(ss, kp=kp, ki=ki, kd=kd) == bool(ref.contains(kp, ki))
    got = sbl.stable_region(ss, kd=kd, resolution=24)
    same([list(x) for x in got.kp_intervals], [list(x) for x in ref.kp_intervals], True)


def test_adaptive_simulator_takes_plant_objects():
    """numeric.adaptive.simulate_adaptive takes the same plant forms (issue 12 item 5): a
    TransferFunction gives the (num, den) run exactly (the same coefficients), a StateSpace to
    rounding (1e-12 absolute on a unit step response); a biproper or MIMO plant is refused."""
    import control

    from numeric.adaptive import simulate_adaptive
    from numeric.simulate import PID

    t = np.linspace(0.0, 2.0, 2001)
    G = control.tf([1.0], [1.0, 2.0, 1.0])
    pid = [PID(1.0, 1.0, 0.1, N=50.0)]
    ref = simulate_adaptive(([1.0], [1.0, 2.0, 1.0]), pid, t, alpha=0.0)
    a = simulate_adaptive(G, pid, t, alpha=0.0)
    b = simulate_adaptive([G, control.ss(G)], pid, t, alpha=0.0)
    np.testing.assert_array_equal(a.y, ref.y)
    np.testing.assert_allclose(b.y[1], ref.y[0], rtol=0, atol=1e-12)
    for bad in (control.tf([1.0, 0.0, 0.0], [1.0, 2.0, 1.0]),
                control.ss([[0.0, 1.0], [-1.0, -1.0]], [[0.0, 1.0], [1.0, 0.0]], [[1.0, 0.0]],
                           [[0.0, 0.0]])):
        with pytest.raises(InputError):
            simulate_adaptive(bad, pid, t, alpha=0.0)
