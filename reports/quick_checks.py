"""Quick checks: the derivations of ``derive/`` checked by the build itself (issue 16 item 6).

The registry (:mod:`derive.checks`) names the tests and study computations that verify each
derivation; the tests run in ``make test``, not in a build.  A *quick check* is a small function
here that compares one registered derivation with an independent numeric computation
(python-control, NumPy, SciPy) on one thesis case, in a few milliseconds, so every build shows a
result of its own on the "Derivations and their checks" page:

- declared with :func:`quick` ``("module.function", compares, tolerance=...)``, keyed by the
  registry's ``module.function`` (``tests/test_quick_checks.py`` fails when a key names no
  registered derivation);
- a check returns the measured difference (a float); it passes when ``difference <= tolerance``
  (a NaN or an exception fails it, with the error line);
- :func:`run` runs them in-process (every check, whatever the others do: a failing check is a
  result, never an abort); :func:`results` takes the result from the build's cache when the
  sources it belongs to are unchanged (:func:`cache_key`: the source digest of ``derive/``,
  ``numeric/``, ..., this file and the library versions), else runs them and stores it.

The result holds no time (the report is byte-reproducible); it records the source digest it
belongs to.  These checks live in ``reports/`` because they use numpy and python-control, which
``derive/`` may not import; they leave the derivation modules' source alone.
"""

from __future__ import annotations

import copy
import hashlib
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

__all__ = ["QuickCheck", "QUICK_CHECKS", "FORMAT", "quick", "run", "run_one", "results",
           "cache_key", "payload_problem", "summary", "summary_of_manifest"]

#: Format of a stored result (part of its cache key).
FORMAT = 1
_SOURCE = Path(__file__).resolve()


@dataclass(frozen=True)
class QuickCheck:
    """One quick check: the registry key ``"module.function"`` of the derivation it checks,
    what it compares (one line), the tolerance on the difference it returns, and the check."""

    key: str
    compares: str
    tolerance: float
    func: Callable[[], float]


#: The declared quick checks by registry key (a derivation has at most one).
QUICK_CHECKS: dict[str, QuickCheck] = {}


def quick(key: str, compares: str, *, tolerance: float) -> Callable:
    """Declare the decorated function ``() -> difference`` the quick check of the derivation
    ``key`` (``"derive.routh.root_counts"``); it passes when ``difference <= tolerance``."""
    if key in QUICK_CHECKS:
        raise ValueError(f"{key} has a quick check already")
    if not compares.strip():
        raise ValueError("a quick check says what it compares")
    if not (tolerance >= 0 and math.isfinite(tolerance)):
        raise ValueError(f"tolerance must be finite and >= 0, not {tolerance!r}")

    def register(func: Callable[[], float]) -> Callable[[], float]:
        QUICK_CHECKS[key] = QuickCheck(key, compares.strip(), float(tolerance), func)
        return func

    return register


# ---------------------------------------------------------------------------------------------
# running them


def run_one(check: QuickCheck) -> dict:
    """``{"status": "passed"|"failed", "difference", "tolerance", "compares", "error"}`` of one
    check; an exception or a non-finite difference is ``failed`` (``error`` says why)."""
    out = {"compares": check.compares, "tolerance": check.tolerance, "difference": None,
           "error": None}
    try:
        diff = float(check.func())
    except Exception as exc:  # noqa: BLE001 (a failing check is a result, not an abort)
        text = str(exc).strip().splitlines()
        out["error"] = f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ")
        return {"status": "failed", **out}
    if not math.isfinite(diff):
        out["error"] = f"the difference is {diff}"
        return {"status": "failed", **out}
    out["difference"] = diff
    return {"status": "passed" if diff <= check.tolerance else "failed", **out}


def run(checks: dict[str, QuickCheck] | None = None, *, sources: str = "") -> dict:
    """Run ``checks`` (default :data:`QUICK_CHECKS`) in this process, sorted by key:
    ``{"format", "sources", "results": {key: run_one(...)}}``.  NumPy's floating-point
    warnings are silenced while they run (a check reports what it measures)."""
    import numpy as np

    checks = QUICK_CHECKS if checks is None else checks
    with np.errstate(all="ignore"):
        res = {k: run_one(checks[k]) for k in sorted(checks)}
    return {"format": FORMAT, "sources": sources, "results": res}


def cache_key(sources: str, versions: dict) -> str:
    """The cache key of the quick checks' result: :data:`FORMAT`, the source digest
    (:func:`reports.cache.source_digest`: ``derive/``, ``numeric/``, ...), the text of this
    module, the thesis input tables the checks read (``derive/data/inputs.toml``, which the
    source digest leaves out) and the library versions."""
    from derive import inputs
    from reports.cache import canonical_json, sha256_text

    return sha256_text(canonical_json({
        "quick_checks": FORMAT, "sources": sources, "versions": versions,
        "module": hashlib.sha256(_SOURCE.read_bytes()).hexdigest(),
        "inputs": hashlib.sha256(Path(inputs.DATA_FILE).read_bytes()).hexdigest()}))


def payload_problem(payload) -> str | None:
    """What is wrong with a stored result (``None``: usable)."""
    if not isinstance(payload, dict) or set(payload) != {"format", "sources", "results"}:
        return "not a quick-check result"
    if payload["format"] != FORMAT or not isinstance(payload["results"], dict):
        return "another format"
    for r in payload["results"].values():
        if not isinstance(r, dict) or r.get("status") not in ("passed", "failed"):
            return "a result without a status"
    return None


#: What :func:`run` gave in this process, by the checks run (their keys and functions): the
#: code a process runs is the code it imported, whatever happens to the files later.
_MEMORY: dict[tuple, dict] = {}


def results(cache, sources: str, versions: dict) -> dict:
    """The quick checks' result for the build of these sources (its
    :func:`reports.cache.source_digest`): from ``cache`` (a :class:`reports.cache.Cache`) when
    stored, else from this process's earlier run of the same checks or :func:`run`, and
    stored."""
    key = cache_key(sources, versions)
    payload = cache.load(key, check=payload_problem)
    if payload is None:
        memo = tuple(sorted((k, id(c.func)) for k, c in QUICK_CHECKS.items()))
        if memo not in _MEMORY:
            _MEMORY[memo] = run()["results"]
        payload = {"format": FORMAT, "sources": sources,
                   "results": copy.deepcopy(_MEMORY[memo])}
        cache.store(key, payload)
    return payload


def summary(payload: dict | None) -> dict:
    """``{"total", "passed", "failed": [key, ...]}`` of a result (the build's summary)."""
    if not payload:
        return {"total": 0, "passed": 0, "failed": []}
    res = payload["results"]
    return {"total": len(res), "passed": sum(r["status"] == "passed" for r in res.values()),
            "failed": [k for k, r in res.items() if r["status"] != "passed"]}


def summary_of_manifest(value) -> dict:
    """The :func:`summary` a report manifest recorded (a warm build that rewrites nothing
    reports it), or the empty summary when it holds none of that shape."""
    if (isinstance(value, dict) and set(value) == {"total", "passed", "failed"}
            and isinstance(value["total"], int) and isinstance(value["passed"], int)
            and isinstance(value["failed"], list)
            and all(isinstance(k, str) for k in value["failed"])):
        return {"total": value["total"], "passed": value["passed"],
                "failed": list(value["failed"])}
    return summary(None)


# ---------------------------------------------------------------------------------------------
# helpers of the checks


def _floats(coeffs) -> list[float]:
    return [float(c) for c in coeffs]


def _root_distance(got, want) -> float:
    """max |difference| of two root sets (each root of ``want`` paired with the nearest
    unpaired root of ``got``), relative to max(1, the largest |root|)."""
    import numpy as np

    got, want = list(np.asarray(got, complex)), np.asarray(want, complex)
    if len(got) != len(want):
        return math.inf
    worst = 0.0
    for r in want:
        k = int(np.argmin([abs(g - r) for g in got]))
        worst = max(worst, abs(got.pop(k) - r))
    return worst / max(1.0, float(np.max(np.abs(want))) if len(want) else 1.0)


def _lfc_case_1() -> dict[str, float]:
    """6.4.1.1 Case 1 (the non-reheat area), floats, from the thesis input tables."""
    from derive import inputs

    return {k: float(v) for k, v in inputs.values("lfc_case_1").items()}


def _case_1_plant():
    """``(num, den)`` highest power first of ``K_P / ((T_P s + 1)(T_G s + 1)(T_T s + 1))``,
    the open Case 1 blocks (no droop), by NumPy polynomial products."""
    import numpy as np

    p = _lfc_case_1()
    den = np.polymul(np.polymul([p["T_P"], 1.0], [p["T_G"], 1.0]), [p["T_T"], 1.0])
    return [p["K_P"]], list(den)


#: A PID of the size the Chapter 6 designs have (Kp, Ki, Kd); the checks need one point.
_GAINS = (0.6, 0.4, 0.2)


def _feedback_poles(num, den, kp, ki, kd):
    """python-control's closed-loop poles of ``C G`` in unity feedback, ``C`` the PID."""
    import control

    return control.feedback(control.tf([kd, kp, ki], [1.0, 0.0]) * control.tf(num, den),
                            1).poles()


def _np_roots(coeffs_high_first):
    import numpy as np

    return np.roots(_floats(coeffs_high_first))


# ---------------------------------------------------------------------------------------------
# the checks


@quick("derive.polynomials.pid_loop_polynomial",
       "roots of (3.19) for the Case 1 plant and a PID vs python-control's feedback poles",
       tolerance=1e-9)
def _pid_loop_polynomial() -> float:
    from derive import polynomials

    num, den = _case_1_plant()
    p = polynomials.pid_loop_polynomial(num, den, *_GAINS)
    return _root_distance(_np_roots(p.all_coeffs()), _feedback_poles(num, den, *_GAINS))


@quick("derive.polynomials.pi_loop_polynomial",
       "roots of the PI loop for the Case 1 plant vs python-control's feedback poles",
       tolerance=1e-9)
def _pi_loop_polynomial() -> float:
    from derive import polynomials

    num, den = _case_1_plant()
    kp, ki, _ = _GAINS
    p = polynomials.pi_loop_polynomial(num, den, kp, ki)
    return _root_distance(_np_roots(p.all_coeffs()), _feedback_poles(num, den, kp, ki, 0.0))


@quick("derive.polynomials.poly_from_roots",
       "the coefficients of the polynomial with roots -1, -2, -5, 3 vs numpy.poly",
       tolerance=0.0)
def _poly_from_roots() -> float:
    import numpy as np

    from derive import polynomials

    roots = [-1, -2, -5, 3]
    got = _floats(polynomials.poly_from_roots(roots).all_coeffs())
    return float(np.max(np.abs(np.array(got) - np.poly(roots))))


def _rhp(coeffs_high_first) -> int:
    return int(sum(r.real > 0 for r in _np_roots(coeffs_high_first)))


def _unstable_loop():
    """(3.19) of the Case 1 plant with a PI that destabilises it (Kp, Ki = 5, 1), in exact
    rationals: two right-half-plane roots (numpy.roots), for the Routh checks."""
    import sympy

    from derive import polynomials

    num, den = _case_1_plant()
    p = polynomials.pid_loop_polynomial([sympy.Rational(repr(float(x))) for x in num],
                                        [sympy.Rational(repr(float(x))) for x in den],
                                        5, 1, 0)
    return p


@quick("derive.routh.root_counts",
       "right-half-plane roots counted exactly vs numpy.roots, (3.19) of Case 1 with "
       "Kp, Ki, Kd = 5, 1, 0",
       tolerance=0.0)
def _root_counts() -> float:
    from derive import routh

    p = _unstable_loop()
    counts = routh.root_counts(p)
    want = _rhp(p.all_coeffs())
    return float(abs(counts.rhp - want) + (want == 0))  # the case has RHP roots


@quick("derive.routh.routh_array",
       "sign changes of the first column (5.24) vs right-half-plane roots by numpy.roots, "
       "(3.19) of Case 1 with Kp, Ki, Kd = 5, 1, 0",
       tolerance=0.0)
def _routh_array() -> float:
    from derive import routh

    p = _unstable_loop()
    arr = routh.routh_array(p)
    col = [float(r[0]) for r in arr.rows]
    changes = sum((a > 0) != (b > 0) for a, b in zip(col, col[1:], strict=False))
    want = _rhp(p.all_coeffs())
    return float(abs(changes - want) + (want == 0))


@quick("derive.routh.critical_values",
       "the critical K of s^3 + 2 s^2 + 3 s + K vs the imaginary-axis crossing: "
       "min |Re root| there (numpy.roots)",
       tolerance=1e-9)
def _critical_values() -> float:
    import numpy as np
    import sympy

    from derive import routh

    s, k = sympy.symbols("s K")
    crit = [float(v) for v in routh.critical_values(s**3 + 2 * s**2 + 3 * s + k, k, s)]
    if len(crit) != 1:
        return math.inf
    return float(np.min(np.abs(np.roots([1.0, 2.0, 3.0, crit[0]]).real)))


@quick("derive.sbl.characteristic",
       "roots of (2.21) for the Case 1 plant and a PID vs python-control's feedback poles",
       tolerance=1e-9)
def _sbl_characteristic() -> float:
    import sympy

    from derive import sbl

    num, den = _case_1_plant()
    kp, ki, kd = _GAINS
    expr = sbl.characteristic(num, den).subs({sbl.Kp: kp, sbl.Ki: ki, sbl.Kd: kd})
    p = sympy.Poly(expr, sbl.s)
    return _root_distance(_np_roots(p.all_coeffs()), _feedback_poles(num, den, *_GAINS))


@quick("derive.sbl.boundary_functions",
       "|Delta(j w)| at the boundary gains (2.30)-(2.31) of the Case 1 plant (w = 1.3, "
       "Kd = 0.2), relative to the size of its terms, by numpy.polyval",
       tolerance=1e-12)
def _sbl_boundary() -> float:
    import numpy as np

    from derive import sbl

    num, den = _case_1_plant()
    om, kd = 1.3, _GAINS[2]
    b = sbl.boundary_functions(num, den)
    kp, ki = (float(b[k].subs({sbl.w: om, sbl.Kd: kd})) for k in ("Kp", "Ki"))
    jw = 1j * om
    terms = [jw * np.polyval(den, jw), (kd * jw**2 + kp * jw + ki) * np.polyval(num, jw)]
    return float(abs(sum(terms)) / max(abs(t) for t in terms))


@quick("derive.models.lfc.plant",
       "Delta f/u of (6.1), Case 1, vs python-control's feedback of the blocks with the droop "
       "1/R: max |difference| of the frequency responses at 5 points, relative",
       tolerance=1e-12)
def _lfc_plant() -> float:
    import control

    from derive.models import lfc

    GG, GT, GP = _case_1_blocks()
    theirs = control.feedback(GG * GT * GP, 1.0 / _lfc_case_1()["R"])
    return _lfc_frequency_distance(lfc.plant("nonreheat"), lfc.symbols(), theirs)


@quick("derive.worst_case.loop_polynomial",
       "roots of the PID loop (6.15) of Case 1 vs python-control's feedback poles of the "
       "droop-closed plant with the PID",
       tolerance=1e-9)
def _worst_case_loop() -> float:
    import control
    import sympy

    from derive import worst_case as wc

    p = _lfc_case_1()
    at = {wc.SYMBOLS[k]: v for k, v in p.items()}
    at.update(dict(zip(wc.GAIN_SYMBOLS, _GAINS, strict=True)))
    coeffs = [float(sympy.sympify(c).subs(at)) for c in wc.loop_polynomial("nonreheat")]
    num, den = _case_1_plant()
    plant = control.feedback(control.tf(num, den), 1.0 / p["R"])
    kp, ki, kd = _GAINS
    poles = control.feedback(control.tf([kd, kp, ki], [1.0, 0.0]) * plant, 1).poles()
    return _root_distance(_np_roots(coeffs[::-1]), poles)


@quick("derive.worst_case.characteristic_polynomial",
       "roots of the droop-closed denominator (6.2) of Case 1 vs python-control's poles of "
       "feedback(G, 1/R)",
       tolerance=1e-9)
def _worst_case_characteristic() -> float:
    import control
    import sympy

    from derive import worst_case as wc

    p = _lfc_case_1()
    at = {wc.SYMBOLS[k]: v for k, v in p.items()}
    coeffs = [float(sympy.sympify(c).subs(at)) for c in wc.characteristic_polynomial("nonreheat")]
    num, den = _case_1_plant()
    poles = control.feedback(control.tf(num, den), 1.0 / p["R"]).poles()
    return _root_distance(_np_roots(coeffs[::-1]), poles)


@quick("derive.lqg.lqg_symbolic",
       "the closed-form regulator and filter gains (3.117), (3.120) for n = 2 vs "
       "python-control's lqr and lqe (Riccati equations solved numerically), relative",
       tolerance=1e-9)
def _lqg() -> float:
    import control
    import numpy as np

    from derive import lqg

    vals = {lqg.a0: 2.0, lqg.a1: 3.0, lqg.b: 1.5, lqg.c: 1.0, lqg.q1: 4.0, lqg.q2: 1.0,
            lqg.r: 0.5, lqg.w: 2.0, lqg.v: 0.1}
    sol = lqg.lqg_symbolic(2)
    A, B, C = (np.array(M.subs(vals).tolist(), dtype=float) for M in (sol.A, sol.B, sol.C))
    K = np.array(sol.K.subs(vals).tolist(), dtype=float)
    L = np.array(sol.L.subs(vals).tolist(), dtype=float)
    # the weights of the module docstring: Q = diag(q1, q2), R = r; process noise w on the
    # input channel, measurement noise v
    Kn, _, _ = control.lqr(A, B, np.diag([vals[lqg.q1], vals[lqg.q2]]), [[vals[lqg.r]]])
    Ln, _, _ = control.lqe(A, B, C, [[vals[lqg.w]]], [[vals[lqg.v]]])
    return float(max(np.max(np.abs(K - Kn)) / np.max(np.abs(Kn)),
                     np.max(np.abs(L - Ln)) / np.max(np.abs(Ln))))


@quick("derive.kharitonov.kharitonov_polynomials",
       "the four Kharitonov polynomials (6.9)-(6.12) of an interval quintic vs the four corner "
       "patterns of Kharitonov's theorem written out here (which is called K1..K4 aside): the "
       "number of coefficients that differ",
       tolerance=0.0)
def _kharitonov() -> float:
    from derive import kharitonov

    lo, hi = [1, 2, 3, 4, 5, 6], [11, 12, 13, 14, 15, 16]
    # lower/upper for s^0, s^1, ...: the four periodic patterns of period 4
    patterns = ("lluull", "uulluu", "luullu", "ulluul")
    want = sorted(tuple(lo[k] if p == "l" else hi[k] for k, p in enumerate(pat))
                  for pat in patterns)
    got = sorted(tuple(int(c) for c in reversed(poly.all_coeffs()))
                 for poly in kharitonov.kharitonov_polynomials(lo, hi).values())
    if len(got) != len(want) or any(len(g) != len(w) for g, w in zip(got, want, strict=False)):
        return math.inf
    return float(sum(a != b for g, w in zip(got, want, strict=True)
                     for a, b in zip(g, w, strict=True)))


@quick("derive.cips_mass.printed_quadratic_roots",
       "the roots of a quadratic a M^2 + b M + c vs numpy.roots, relative",
       tolerance=1e-12)
def _printed_quadratic_roots() -> float:
    import numpy as np

    from derive import cips_mass

    a, b, c = 1.5, -7.25, 3.0
    got = cips_mass.printed_quadratic_roots(a, b, c)
    want = np.sort(np.roots([a, b, c]).real)
    return float(np.max(np.abs(np.array(got) - want) / np.abs(want)))


def _lfc_frequency_distance(expr, S, theirs) -> float:
    """max relative |difference| of the frequency responses of the SymPy transfer function
    ``expr`` (in ``S.s``, Case 1 values substituted) and the python-control system ``theirs``
    at 5 frequencies (0.01 to 30 rad/s)."""
    import numpy as np
    import sympy

    at = {getattr(S, k): sympy.Rational(str(v)) for k, v in _lfc_case_1().items()}
    num, den = (sympy.Poly(e, S.s).all_coeffs()
                for e in sympy.fraction(sympy.cancel(expr.subs(at))))
    w = 1j * np.array([0.01, 0.3, 1.0, 3.0, 30.0])
    ours = np.polyval(_floats(num), w) / np.polyval(_floats(den), w)
    want = theirs(w)
    return float(np.max(np.abs(ours - want) / np.abs(want)))


def _case_1_blocks():
    """python-control's governor, turbine and power system of Case 1 (Fig. 6.3)."""
    import control

    p = _lfc_case_1()
    return (control.tf([1.0], [p["T_G"], 1.0]), control.tf([1.0], [p["T_T"], 1.0]),
            control.tf([p["K_P"]], [p["T_P"], 1.0]))


@quick("derive.models.lfc.open_loop",
       "G_G G_T G_P of Case 1 (6.1) vs python-control's series of the three blocks: max "
       "relative |difference| of the frequency responses at 5 points",
       tolerance=1e-12)
def _lfc_open_loop() -> float:
    from derive.models import lfc

    GG, GT, GP = _case_1_blocks()
    return _lfc_frequency_distance(lfc.open_loop("nonreheat"), lfc.symbols(), GG * GT * GP)


@quick("derive.models.lfc.load_path",
       "Delta f/Delta P_d of Case 1 with the PID u = -C Delta f vs python-control's "
       "-feedback(G_P, G_T G_G (C + 1/R)): max relative |difference| of the frequency "
       "responses at 5 points",
       tolerance=1e-12)
def _lfc_load_path() -> float:
    import control
    import sympy

    from derive.models import lfc

    S = lfc.symbols()
    kp, ki, kd = _GAINS
    p = _lfc_case_1()
    GG, GT, GP = _case_1_blocks()
    C = control.tf([kd, kp, ki], [1.0, 0.0])
    # Delta f = -G_P P_d + G_P G_T G_G (u - Delta f / R), u = -C Delta f
    theirs = -control.feedback(GP, GT * GG * (C + 1.0 / p["R"]))
    expr = lfc.load_path("nonreheat").subs({S.Kp: sympy.Rational(str(kp)),
                                            S.Ki: sympy.Rational(str(ki)),
                                            S.Kd: sympy.Rational(str(kd))})
    return _lfc_frequency_distance(expr, S, theirs)


@quick("derive.worst_case.block_plant",
       "num/den of G_G G_T G_P, Case 1, vs python-control's series of the three blocks: max "
       "relative |difference| of the frequency responses at 5 points",
       tolerance=1e-12)
def _worst_case_block_plant() -> float:
    from types import SimpleNamespace

    from derive import worst_case as wc

    num, den = wc.block_plant("nonreheat")
    GG, GT, GP = _case_1_blocks()
    S = SimpleNamespace(s=wc.s, **{k: wc.SYMBOLS[k] for k in _lfc_case_1()})
    return _lfc_frequency_distance(num / den, S, GG * GT * GP)


@quick("derive.sbl.delta_jw",
       "real and imaginary parts (2.24) of Delta(j w) for the Case 1 plant and a PID at "
       "w = 0.7 vs numpy.polyval of s D + (Kd s^2 + Kp s + Ki) N at s = j w, relative",
       tolerance=1e-12)
def _sbl_delta_jw() -> float:
    import numpy as np

    from derive import sbl

    num, den = _case_1_plant()
    kp, ki, kd = _GAINS
    om = 0.7
    re, im = sbl.delta_jw(num, den)
    at = {sbl.w: om, sbl.Kp: kp, sbl.Ki: ki, sbl.Kd: kd}
    ours = complex(float(re.subs(at)), float(im.subs(at)))
    jw = 1j * om
    want = jw * np.polyval(den, jw) + (kd * jw**2 + kp * jw + ki) * np.polyval(num, jw)
    return float(abs(ours - want) / abs(want))


@quick("derive.routh.hurwitz_intervals",
       "the K interval where s^3 + 2 s^2 + 3 s + K is Hurwitz vs numpy.roots: the largest "
       "real part at K just inside (negative) and just outside (positive) each end",
       tolerance=0.0)
def _hurwitz_intervals() -> float:
    import numpy as np
    import sympy

    from derive import routh

    s, k = sympy.symbols("s K")
    found = routh.hurwitz_intervals(s**3 + 2 * s**2 + 3 * s + k, k, s)
    if len(found) != 1:
        return math.inf
    lo, hi = (float(v) for v in _ends(found[0]))
    def worst(kv):
        return float(np.max(np.roots([1.0, 2.0, 3.0, kv]).real))

    eps = 1e-6
    bad = [worst(lo + eps) >= 0, worst(hi - eps) >= 0, worst(lo - eps) < 0, worst(hi + eps) < 0]
    return float(sum(bad))


def _ends(interval):
    """``(lower, upper)`` of an interval as :func:`derive.routh.hurwitz_intervals` gives it."""
    if hasattr(interval, "start") and hasattr(interval, "end"):
        return interval.start, interval.end
    return interval[0], interval[1]


@quick("derive.imc.pid_gains",
       "the closed loop of the PID (2.20) on the plant (2.9) vs the IMC target G Q (2.15): "
       "python-control's feedback against numpy.polyval at 5 frequencies, relative "
       "(a0, a1, b0, b1, b2, lambda = -1, 2, 1, 3, 2, 0.5)",
       tolerance=1e-12)
def _imc_pid_gains() -> float:
    import control
    import numpy as np

    from derive import imc

    vals = {imc.a0: -1.0, imc.a1: 2.0, imc.b0: 1.0, imc.b1: 3.0, imc.b2: 2.0, imc.lam: 0.5}
    g = {k: float(v.subs(vals)) for k, v in imc.pid_gains().items()}
    G = control.tf([-1.0, 2.0], [1.0, 3.0, 2.0])
    C = control.tf([g["Kd"], g["Kp"], g["Ki"]], [1.0, 0.0])
    w = 1j * np.array([0.01, 0.3, 1.0, 3.0, 30.0])
    q = np.polyval([1.0, 3.0, 2.0], w) / (2.0 * (1.0 + 0.5 * w))  # Q = F / G_m
    want = np.polyval([-1.0, 2.0], w) / np.polyval([1.0, 3.0, 2.0], w) * q
    got = control.feedback(C * G, 1)(w)
    return float(np.max(np.abs(got - want) / np.abs(want)))


@quick("derive.sbl.even_odd",
       "Pe(-w^2) + j w Po(-w^2) (2.23) of the Case 1 denominator at w = 0.7 vs numpy.polyval "
       "of the polynomial at s = j w, relative",
       tolerance=1e-12)
def _sbl_even_odd() -> float:
    import numpy as np

    from derive import sbl

    _, den = _case_1_plant()
    om = 0.7
    even, odd = sbl.even_odd(den)
    ours = complex(float(even.subs(sbl.w, om)), om * float(odd.subs(sbl.w, om)))
    want = np.polyval(den, 1j * om)
    return float(abs(ours - want) / abs(want))


def _boundary_residual(gains: dict, kd: float, om: float = 1.3) -> float:
    """|Delta(j w)| relative to its terms at the boundary gains ``gains`` (SymPy, in w and
    maybe K_d) for the Case 1 plant: 0 when the gains put a root at j w."""
    import numpy as np

    from derive import sbl

    num, den = _case_1_plant()
    kp, ki = (float(gains[k].subs({sbl.w: om, sbl.Kd: kd})) for k in ("Kp", "Ki"))
    jw = 1j * om
    terms = [jw * np.polyval(den, jw), (kd * jw**2 + kp * jw + ki) * np.polyval(num, jw)]
    return float(abs(sum(terms)) / max(abs(t) for t in terms))


@quick("derive.sbl.closed_form",
       "|Delta(j w)| at the simplified boundary gains (2.30)-(2.31) of the Case 1 plant "
       "(w = 1.3, Kd = 0.2), relative to the size of its terms, by numpy.polyval",
       tolerance=1e-12)
def _sbl_closed_form() -> float:
    from derive import sbl

    num, den = _case_1_plant()
    return _boundary_residual(sbl.closed_form(num, den), _GAINS[2])


@quick("derive.sbl.printed_boundary",
       "|Delta(j w)| at the printed boundary (2.30)-(2.31) with Kd = 0 (where the print is "
       "right) for the Case 1 plant at w = 1.3, relative to the size of its terms",
       tolerance=1e-12)
def _sbl_printed_boundary() -> float:
    from derive import sbl

    num, den = _case_1_plant()
    return _boundary_residual(sbl.printed_boundary(num, den), 0.0)


@quick("derive.models.lfc.governor",
       "G_G of Case 1 vs python-control's tf(1, [T_G, 1]): frequency responses at 5 points",
       tolerance=1e-12)
def _lfc_governor() -> float:
    from derive.models import lfc

    return _lfc_frequency_distance(lfc.governor(), lfc.symbols(), _case_1_blocks()[0])


@quick("derive.models.lfc.turbine",
       "the reheat turbine (6.3) at Case 1 and the Case 2 centres T_R, c vs python-control's "
       "tf(1, [T_T, 1]) (c + (1 - c) tf(1, [T_R, 1])): frequency responses at 5 points",
       tolerance=1e-12)
def _lfc_turbine() -> float:
    import control
    import sympy

    from derive import inputs
    from derive.models import lfc

    S = lfc.symbols()
    centre = {k: float(v) for k, v in inputs.values("lfc_reheat_centre").items()}
    expr = lfc.turbine(reheat=True).subs({S.T_R: sympy.Rational(str(centre["T_R"])),
                                          S.c: sympy.Rational(str(centre["c"]))})
    hp = _case_1_blocks()[1]
    theirs = hp * (centre["c"] + (1 - centre["c"]) * control.tf([1.0], [centre["T_R"], 1.0]))
    return _lfc_frequency_distance(expr, S, theirs)


@quick("derive.models.lfc.power_system",
       "the New England area G3 (Table 6.7) 1/(2 H s + D) (6.33) vs python-control's "
       "tf(1, [2 H, D]): frequency responses at 5 points",
       tolerance=1e-12)
def _lfc_power_system() -> float:
    import control
    import numpy as np
    import sympy

    from derive import inputs
    from derive.models import lfc

    S = lfc.symbols()
    H, D = (float(v) for v in inputs.values("table_6_7")["G3"][:2])
    expr = lfc.power_system("inertia").subs({S.H: sympy.Rational(str(H)),
                                             S.D: sympy.Rational(str(D))})
    num, den = (sympy.Poly(e, S.s).all_coeffs() for e in sympy.fraction(sympy.cancel(expr)))
    w = 1j * np.array([0.01, 0.3, 1.0, 3.0, 30.0])
    ours = np.polyval(_floats(num), w) / np.polyval(_floats(den), w)
    want = control.tf([1.0], [2 * H, D])(w)
    return float(np.max(np.abs(ours - want) / np.abs(want)))
