"""``pidkit plant analyse``: everything the project derives, for the user's own plant file.

For a :class:`numeric.plant.PlantFile` (a transfer function in named parameters with nominal
values and intervals), :func:`analyse` derives symbolically, evaluates by generated code and
cross-checks numerically:

1. **Design** -- the QRAWCP PID (thesis Sections 3.2-3.3, (3.11)-(3.21)) of the nominal plant by
   :func:`numeric.qrawcp.design` (the file's ``q``, ``r``, ``lam_rule``), or the file's fixed
   ``[controller]``: gains, the added pole ``lam``, the rule and why, matched coefficients and
   residuals, the closed-loop poles and whether the nominal loop is stable (exact Routh test).
2. **Loop polynomial** ``s den + num (Kd s^2 + Kp s + Ki)`` (3.19) with the designed gains in the
   named parameters (:func:`derive.plantfile.loop_coefficients`).
3. **Bounds** -- for each parameter of ``[analysis] bounds``, the others at nominal: the Routh
   array, Krishnamurthi's critical values and the exact Hurwitz intervals
   (:func:`derive.routh.routh_analysis`; Section 5.4, (5.22)-(5.30)).
4. **Kharitonov** -- the loop coefficients' exact extremes over the parameter box
   (:func:`derive.worst_case.box_extremes`, the method per coefficient), the Kharitonov verdict
   on that coefficient box (:func:`numeric.kharitonov.kharitonov_analysis`; (5.78), (6.8)-(6.12))
   and the true verdict for the parameter box, which the coefficient box over-bounds: exact for
   one uncertain parameter (its Hurwitz intervals), the edge theorem for a family affine in the
   parameters (:func:`numeric.kharitonov.edge_check`), else a sampled check
   (:func:`numeric.kharitonov.box_check`, said so).
5. **SBL** -- the stability boundary locus at the designed ``Kd`` (Section 2.7,
   :func:`numeric.sbl.stable_region`) for the nominal plant, and the common region of the
   Kharitonov plants of the plant's coefficient box (Section 5.5.1.3,
   :func:`numeric.sbl.common_stable_region`); whether the designed ``(Kp, Ki)`` lies in each.
6. **Adaptive law** (4.8)-(4.14) for the plant in its parameters (:func:`derive.adaptive.law`).
7. **Specs** -- the nominal loop's unit-step response (:func:`numeric.simulate.simulate`, ideal
   PID on the error), its specs (:func:`numeric.stepspecs.step_specs`), indices (2.32)
   (:func:`numeric.indices.performance_indices`) and margins
   (:func:`numeric.margins.loop_robustness`).

Every symbolic result has a numeric cross-check (:class:`CrossCheck`: ``id``, the symbolic and
the numeric value, the tolerance, and ``agree`` *computed* from them): closed-loop poles against
python-control's ``feedback``, the matched coefficients against the target, the symbolic loop
polynomial against numpy products, Routh intervals against a root scan, Krishnamurthi values
against symmetric root pairs, coefficient bounds against sampled members of the box, the
Kharitonov verdict against sampled members, the box verdict against a sampled check, SBL
membership against the exact Routh test, the adaptive law on states of the plant's state-space
realisation, the step response against python-control's ``forced_response``, its final value
against the closed-loop DC gain, the ISE against the Lyapunov integral and the margins against
our own frequency scan.  Cross-checks run with numpy warnings silenced (:func:`_quiet`); a
non-finite value makes the check disagree, it never leaks a warning.

The result, :class:`PlantAnalysis`, holds plain JSON-ready sections (``to_json``/``from_json``),
so a report can render it from the object or from its JSON.
"""

from __future__ import annotations

import contextlib
import itertools
import math
import time
import warnings
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np
import sympy

from derive import plantfile as dp
from derive import worst_case as dw
from derive.errors import InputError
from derive.routh import hurwitz_rational, routh_analysis
from numeric.plant import PlantFile

__all__ = ["CrossCheck", "PlantAnalysis", "analyse", "design_gains", "response_grid"]

FORMAT = 1
"""Version of the analysis result (part of the cache key of ``pidkit plant analyse``)."""
SBL_RESOLUTION = 121
"""Grid of the nominal SBL region (root counts; the outline is the region's own)."""
COMMON_RESOLUTION = 81
"""Grid of the common region of the Kharitonov plants."""
MAX_JSON_POINTS = 400
"""Samples kept per curve (boundary loci, step response) in the JSON."""
MODE_EPS = 1e-4
"""Step-response modes of smaller amplitude do not set the simulation horizon."""
MAX_SIM_SAMPLES = 50_001


# --------------------------------------------------------------------------------------------
# results


@dataclass
class CrossCheck:
    """One symbolic result against an independent numeric computation; ``agree`` is computed
    from the two values and the tolerance (never set by hand)."""

    id: str
    symbolic: Any
    numeric: Any
    tolerance: str
    agree: bool
    note: str = ""

    def to_json(self) -> dict:
        """The fields as a JSON-ready dict (``agree`` a ``bool``).

        Examples
        --------
        >>> CrossCheck("poles", [-1.0], [-1.0], "1e-9", True).to_json()["agree"]
        True
        """
        return {"id": self.id, "symbolic": self.symbolic, "numeric": self.numeric,
                "tolerance": self.tolerance, "agree": bool(self.agree), "note": self.note}


@dataclass
class PlantAnalysis:
    """The analysis of one plant file, section by section (JSON-ready dicts, see the module
    docstring); ``cross_checks`` a list of :class:`CrossCheck` dicts."""

    plant: dict
    design: dict
    loop_polynomial: dict
    bounds: dict
    kharitonov: dict
    sbl: dict
    adaptive_law: dict
    specs: dict
    cross_checks: list
    warnings: list = field(default_factory=list)
    timings: dict = field(default_factory=dict)

    @property
    def cross_checks_agree(self) -> bool:
        return all(c["agree"] for c in self.cross_checks)

    def to_json(self) -> dict:
        """The analysis as one JSON-ready dict (with :data:`FORMAT` and
        ``cross_checks_agree``); :meth:`from_json` reads it back."""
        return {
            "format": FORMAT,
            "plant": self.plant, "design": self.design, "loop_polynomial": self.loop_polynomial,
            "bounds": self.bounds, "kharitonov": self.kharitonov, "sbl": self.sbl,
            "adaptive_law": self.adaptive_law, "specs": self.specs,
            "cross_checks": list(self.cross_checks),
            "cross_checks_agree": self.cross_checks_agree,
            "warnings": list(self.warnings), "timings": dict(self.timings),
        }

    @classmethod
    def from_json(cls, d: dict) -> PlantAnalysis:
        """The analysis from the dict of :meth:`to_json` (extra keys ignored).

        Parameters
        ----------
        d : dict
            What :meth:`to_json` gave (e.g. read back from the cache).
        """
        keys = ("plant", "design", "loop_polynomial", "bounds", "kharitonov", "sbl",
                "adaptive_law", "specs", "cross_checks", "warnings", "timings")
        return cls(**{k: d[k] for k in keys})


# --------------------------------------------------------------------------------------------
# helpers


@contextlib.contextmanager
def _quiet():
    """numpy floating-point warnings and RuntimeWarnings silenced (the caller checks
    finiteness); the command's numeric guard stays in force outside."""
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        yield


def _pairs(z) -> list[list[float]]:
    z = sorted(np.asarray(z, dtype=complex).ravel(), key=lambda v: (v.real, v.imag))
    return [[float(v.real), float(v.imag)] for v in z]


def _text(expr, digits: int = 10) -> str:
    return str(sympy.N(expr, digits))


def _f(x) -> float | None:
    return None if x is None else float(sympy.N(x, 30))


def _fraction(x: float) -> Fraction:
    return Fraction(float(x))


def _hurwitz(coeffs_low) -> bool:
    """Exact Routh test of numeric coefficients (constant first; floats taken exactly)."""
    c = [Fraction(x) if isinstance(x, (int, Fraction)) else
         (Fraction(int(x.p), int(x.q)) if isinstance(x, sympy.Rational) else _fraction(x))
         for x in coeffs_low]
    return hurwitz_rational(c)


def _outward(x, direction: int) -> float:
    """``float(x)`` rounded away from the interval's inside (down for a lower bound,
    ``direction = -1``; up for an upper one) when it is not exactly representable."""
    f = float(sympy.N(x, 30))
    exact = sympy.Rational(x) if isinstance(x, sympy.Rational) else sympy.N(x, 50)
    fr = sympy.Rational(f)
    if (direction < 0 and fr > exact) or (direction > 0 and fr < exact):
        f = math.nextafter(f, -math.inf if direction < 0 else math.inf)
    return f


def _rel(a: float, b: float, floor: float = 1e-300) -> float:
    return abs(a - b) / max(abs(a), abs(b), floor)


def _decimate(n: int, k: int = MAX_JSON_POINTS) -> np.ndarray:
    return np.unique(np.linspace(0, n - 1, min(n, k)).round().astype(int))


def _finite_list(a) -> list:
    return [None if not math.isfinite(float(x)) else float(x) for x in np.asarray(a).ravel()]


def _rings_json(polygons, clipped) -> list[dict]:
    out = []
    for ring, c in zip(polygons, clipped, strict=True):
        idx = _decimate(len(ring))
        r = np.asarray(ring)[idx]
        if not np.array_equal(r[0], r[-1]):
            r = np.vstack([r, r[:1]])
        out.append({"polygon": r.tolist(), "clipped": bool(c)})
    return out


# --------------------------------------------------------------------------------------------
# 1. design


def design_gains(pf: PlantFile) -> tuple[tuple | None, dict]:
    """The PID gains of the analysis and the ``design`` section: the file's fixed
    ``[controller]``, else the QRAWCP design (:func:`numeric.qrawcp.design`) of the nominal
    plant with the file's ``[design]`` options.

    Parameters
    ----------
    pf : PlantFile
        The plant file.

    Returns
    -------
    gains : tuple of float or None
        ``(Kp, Ki, Kd)``; ``None`` when the design does not exist (``section["error"]`` says
        why).
    section : dict
        The ``design`` section (JSON-ready).

    Examples
    --------
    >>> from numeric.plant import from_mapping
    >>> pf = from_mapping({"plant": {"num": "1", "den": "s*(s + a)"}, "parameters": {"a": 1},
    ...                    "controller": {"Kp": 2, "Ki": 1}})
    >>> gains, section = design_gains(pf)
    >>> gains, section["rule"]
    ((2.0, 1.0, 0.0), 'fixed')
    """
    num, den = pf.as_floats()
    if pf.controller is not None:
        c = pf.controller
        return (c.Kp, c.Ki, c.Kd), {
            "source": "controller", "exists": True, "Kp": c.Kp, "Ki": c.Ki, "Kd": c.Kd,
            "lam": None, "rule": "fixed", "rule_reason": "the file's [controller] (no design)",
            "error": None,
        }
    from numeric.qrawcp import design

    opts = pf.design
    kwargs = {"q": None if opts.q is None else list(opts.q), "r": opts.r,
              "lam_rule": opts.lam_rule}
    if opts.delta:
        kwargs["delta"] = opts.delta
    try:
        res = design(num, den, **kwargs)
    except InputError as exc:
        return None, {"source": "qrawcp", "exists": False, "error": str(exc),
                      "Kp": None, "Ki": None, "Kd": None, "lam": None,
                      "rule": opts.lam_rule, "rule_reason": None,
                      "stable": False, "closed_loop_poles": []}
    j = res.to_json()
    out = {"source": "qrawcp", "exists": True, "error": None}
    out.update(j)
    out["rule_reason"] = res.rule_reason or f"the file's lam_rule {opts.lam_rule}"
    return (res.Kp, res.Ki, res.Kd), out


# --------------------------------------------------------------------------------------------
# the analysis


class _Context:
    """What the sections share: the file, the gains (floats and exact), the symbolic loop."""

    def __init__(self, pf: PlantFile, gains):
        self.pf = pf
        self.pe = pf.expressions
        self.gains = gains
        self.exact_gains = tuple(sympy.Rational(float(g)) for g in gains)
        self.loop = dp.loop_coefficients(self.pe, *self.exact_gains)  # constant first
        nom = {self.pe.symbol(k): v for k, v in pf.nominal_values().items()}
        self.loop_nominal = [sympy.expand(c.xreplace(nom)) for c in self.loop]
        while len(self.loop_nominal) > 1 and self.loop_nominal[-1] == 0:
            self.loop_nominal.pop()
        self.nominal_stable = _hurwitz(self.loop_nominal)
        self.checks: list[CrossCheck] = []
        self.routh: dict[str, Any] = {}

    def check(self, id_, symbolic, numeric, tolerance, agree, note="") -> None:
        self.checks.append(CrossCheck(id_, symbolic, numeric, tolerance, bool(agree), note))

    def routh_in(self, name: str):
        if name not in self.routh:
            x = self.pe.symbol(name)
            sub = {self.pe.symbol(k): v for k, v in self.pf.nominal_values().items()
                   if k != name}
            high = [sympy.expand(c.xreplace(sub)) for c in reversed(self.loop)]
            self.routh[name] = routh_analysis(high, x, dp.S)
        return self.routh[name]

    def loop_at(self, points: dict) -> np.ndarray:
        """Loop coefficients (constant first) at parameter points, generated code."""
        return self.pf.coefficients(points, self.gains)[2]


def _design_checks(ctx: _Context, d: dict) -> None:
    """Closed-loop poles three ways; matched coefficients; stability exact vs numeric."""
    import control

    pf = ctx.pf
    num, den = pf.as_floats()
    Kp, Ki, Kd = ctx.gains
    with _quiet():
        G = control.tf(num, den)
        C = control.tf([Kd, Kp, Ki], [1.0, 0.0])
        cl = np.asarray(control.feedback(G * C, 1).poles(), dtype=complex)
        nominal = np.array([float(c) for c in ctx.loop_nominal])
        r_sym = np.roots(nominal[::-1])
    sym = np.array([complex(*p) for p in d["closed_loop_poles"]]) if d.get(
        "closed_loop_poles") else r_sym
    scale = max(1.0, float(np.max(np.abs(r_sym)))) if r_sym.size else 1.0
    tol = 1e-6

    def matched_dist(a, b):
        if a.size != b.size:
            return math.inf
        a = np.sort_complex(a)
        used, worst = set(), 0.0
        for z in a:
            k = min((i for i in range(b.size) if i not in used), key=lambda i: abs(b[i] - z))
            used.add(k)
            worst = max(worst, abs(b[k] - z))
        return worst / scale

    # python-control's feedback keeps a cancelled pole-zero pair out only when it cancels;
    # compare against the roots of the loop polynomial (which keeps every mode)
    dist_cl = matched_dist(r_sym, cl)
    ctx.check("design/closed-loop-poles", _pairs(r_sym), _pairs(cl), f"{tol:g} relative to "
              f"max |pole| = {scale:.6g}", dist_cl <= tol,
              "roots of the symbolic loop polynomial at nominal (numpy) vs python-control "
              "feedback(G C, 1).poles()")
    if d.get("source") == "qrawcp":
        dist = matched_dist(sym, r_sym)
        ctx.check("design/poles-vs-loop-polynomial", d["closed_loop_poles"], _pairs(r_sym),
                  f"{tol:g} relative", dist <= tol,
                  "the design's closed-loop poles vs the roots of the plant file's loop "
                  "polynomial at nominal (den not normalised)")
        target = np.asarray(d["target_poly"], dtype=float)
        achieved = np.asarray(d["achieved_poly"], dtype=float)
        n = target.size - 1
        worst = 0.0
        for j in d["matched"]:
            worst = max(worst, _rel(target[n - j], achieved[n - j], 1.0))
        ctx.check("design/matching", {f"s^{j}": float(target[n - j]) for j in d["matched"]},
                  {f"s^{j}": float(achieved[n - j]) for j in d["matched"]},
                  "1e-09 relative (to max(1, |coefficient|))", worst <= 1e-9,
                  "matched coefficients: target (3.16) from the generated matching formulas vs "
                  "the achieved loop polynomial (3.19) with the computed gains")
        ctx.check("design/stable", bool(ctx.nominal_stable), bool(d["stable"]),
                  "exact (Routh first column in rational arithmetic) vs numpy roots",
                  bool(ctx.nominal_stable) == bool(d["stable"]),
                  "our exact Routh test of the nominal loop vs the design's own verdict "
                  "(numpy roots of its achieved polynomial)")
    lead = float(ctx.loop_nominal[-1])
    ours = nominal / lead
    with _quiet():
        ref = np.polyadd(np.polymul([1.0, 0.0], den), np.polymul(num, [Kd, Kp, Ki]))[::-1]
    ref = ref / ref[-1]
    m = min(ours.size, ref.size)
    worst = max((_rel(a, b, 1e-12 * max(1.0, np.max(np.abs(ref)))) for a, b in
                 zip(ours[:m], ref[:m], strict=True)), default=0.0)
    agree = ours.size == ref.size and worst <= 1e-9
    ctx.check("loop/coefficients", ours.tolist(), ref.tolist(), "1e-09 relative (monic)", agree,
              "symbolic loop polynomial in the parameters at nominal (exact, made monic) vs "
              "numpy products of the nominal plant and the PID")


def _loop_json(ctx: _Context) -> dict:
    n = len(ctx.loop) - 1
    expr = sympy.Add(*(c * dp.S**k for k, c in enumerate(ctx.loop)))
    return {
        "order": "coefficients constant term first",
        "degree": n,
        "coefficients": [_text(c) for c in ctx.loop],
        "nominal": [float(c) for c in ctx.loop_nominal],
        "expression": _text(sympy.collect(sympy.expand(expr), dp.S)),
        "gains": {"Kp": ctx.gains[0], "Ki": ctx.gains[1], "Kd": ctx.gains[2]},
    }


# --------------------------------------------------------------------------------------------
# 3. bounds


def _inside(intervals, lo, hi) -> bool:
    """``[lo, hi]`` lies in one of the open ``intervals`` (ends ``None`` = infinite); exact."""
    for a, b in intervals:
        if bool((a is None or a < lo) and (b is None or hi < b)):
            return True
    return False


def _bounds(ctx: _Context) -> dict:
    out = {}
    for name in ctx.pf.analysis.bounds:
        ra = ctx.routh_in(name)
        p = ctx.pf.parameters[name]
        iv = p.interval
        out[name] = {
            "stable_intervals": [[_f(a), _f(b)] for a, b in ra.stable_intervals],
            "stable_intervals_exact": [[None if a is None else str(a),
                                        None if b is None else str(b)]
                                       for a, b in ra.stable_intervals],
            "critical_values": [_f(c) for c in ra.critical_values],
            "critical_values_exact": [str(c) for c in ra.critical_values],
            "degree_drop": [_f(c) for c in ra.degree_drop],
            "first_column": [_text(c, 8) for c in ra.array.first_column],
            "events": list(ra.array.events),
            "nominal": float(p.nominal),
            "nominal_stable": _inside(ra.stable_intervals, p.nominal, p.nominal),
            "interval": None if iv is None else [float(v) for v in iv],
            "interval_stable": None if iv is None else _inside(ra.stable_intervals, *iv),
            "others": "at nominal",
        }
        _scan_check(ctx, name, ra)
    return out


def _scan_points(ends: list[float]) -> tuple[list[float], list[int]]:
    """Sample points strictly inside every open region between consecutive ``ends`` (and the
    two infinite ones): ``(points, region index)``."""
    ends = sorted(set(ends))
    pts, region = [], []
    fr = (0.02, 0.25, 0.5, 0.75, 0.98)
    if not ends:
        return [-10.0, -1.0, 0.0, 1.0, 10.0], [0] * 5
    w = max(1.0, ends[-1] - ends[0], max(abs(e) for e in ends))
    for k in (10.0, 3.0, 1.0, 0.3, 0.02):
        pts.append(ends[0] - k * w)
        region.append(0)
    for i, (a, b) in enumerate(itertools.pairwise(ends), start=1):
        for f in fr:
            pts.append(a + f * (b - a))
            region.append(i)
    for k in (0.02, 0.3, 1.0, 3.0, 10.0):
        pts.append(ends[-1] + k * w)
        region.append(len(ends))
    return pts, region


def _scan_check(ctx: _Context, name: str, ra) -> None:
    """Routh intervals vs a root scan; Krishnamurthi values vs symmetric root pairs."""
    from numeric.kharitonov import roots

    finite_ends = [e for iv in ra.stable_intervals for e in iv if e is not None]
    ends = [_f(e) for e in finite_ends]
    ends += [_f(c) for c in ra.degree_drop]
    p = ctx.pf.parameters[name]
    pts, _region = _scan_points(ends)
    with _quiet():
        C = ctx.loop_at({name: np.asarray(pts)})
    wrong, undecided = [], 0
    for x, c in zip(pts, C, strict=True):
        expected = _inside(ra.stable_intervals, sympy.Rational(x), sympy.Rational(x))
        try:
            with _quiet():
                r = roots(c)
        except InputError:
            undecided += 1
            continue
        scale = max(1.0, float(np.max(np.abs(r)))) if r.size else 1.0
        mr = float(np.max(r.real)) if r.size else -math.inf
        if abs(mr) <= 1e-9 * scale or np.abs(c[-1]) <= 1e-14 * np.max(np.abs(c)):
            undecided += 1
            continue
        if (mr < 0) != expected:
            wrong.append(x)
    decided = len(pts) - undecided
    ctx.check(
        f"bounds/{name}/root-scan",
        [[_f(a), _f(b)] for a, b in ra.stable_intervals],
        {"points": len(pts), "decided": decided, "wrong": wrong},
        "points 2 % of a region's width (or more) from every end; max Re(root) decided when "
        "|max Re| > 1e-9 max(1, |root|)",
        not wrong and decided >= len(pts) // 2,
        f"{name} sampled in every region between the interval ends (others at nominal {p.nominal}"
        "): Hurwitz (numpy roots) exactly inside the stable intervals",
    )
    crit = [_f(c) for c in ra.critical_values]
    if crit:
        with _quiet():
            C = ctx.loop_at({name: np.asarray(crit)})
        worst = 0.0
        for c in C:
            try:
                with _quiet():
                    r = roots(c)
            except InputError:
                worst = math.inf
                continue
            scale = max(1.0, float(np.max(np.abs(r))))
            best = min((abs(r[i] + r[j]) for i in range(r.size) for j in range(i + 1, r.size)),
                       default=math.inf)
            worst = max(worst, best / scale)
        ctx.check(f"bounds/{name}/critical-values", crit, {"worst_pair_sum": worst},
                  "1e-6 relative to max(1, |root|)", worst <= 1e-6,
                  "at each Krishnamurthi value (s^1 row = 0) the loop has two roots symmetric "
                  "about the origin (an imaginary pair or +-a real pair): min |r_i + r_j|")


# --------------------------------------------------------------------------------------------
# 4. coefficient box, Kharitonov, box verdict


def _coefficient_box(exprs, pf: PlantFile) -> dict:
    """Exact extremes of each expression over the parameter box (outward-rounded floats)."""
    box = pf.symbol_box()
    lower, upper, method, exact, amin, amax = [], [], [], [], [], []
    for e in exprs:
        ex = dw.box_extremes(e, box)
        lower.append(_outward(ex.lower, -1))
        upper.append(_outward(ex.upper, +1))
        method.append(ex.method_text)
        exact.append(bool(ex.exact))
        amin.append({str(k): _f(v) for k, v in ex.argmin.items() if str(k) in pf.box()})
        amax.append({str(k): _f(v) for k, v in ex.argmax.items() if str(k) in pf.box()})
    return {"lower": lower, "upper": upper, "method": method, "exact": exact,
            "argmin": amin, "argmax": amax}


def _sample_points(pf: PlantFile) -> dict[str, np.ndarray]:
    """Vertices + seeded Sobol points of the box (``[analysis] samples``, ``seed``)."""
    from scipy.stats import qmc

    box = pf.box()
    names = list(box)
    lo = np.array([float(box[k][0]) for k in names])
    hi = np.array([float(box[k][1]) for k in names])
    verts = np.array(list(itertools.product(*zip(lo, hi, strict=True))))
    n = pf.analysis.samples
    if n:
        m = max(0, math.ceil(math.log2(n)))
        u = qmc.Sobol(d=len(names), scramble=True, seed=pf.analysis.seed).random_base2(m)
        pts = np.vstack([verts, lo + u * (hi - lo)])
    else:
        pts = verts
    return {k: pts[:, i] for i, k in enumerate(names)}


def _kharitonov(ctx: _Context) -> dict:
    from numeric.kharitonov import box_check, edge_check, kharitonov_analysis

    pf = ctx.pf
    unc = list(pf.box())
    cb = _coefficient_box(ctx.loop, pf)
    out = {
        "order": "coefficients constant term first",
        "uncertain": unc,
        "coefficients": [_text(c) for c in ctx.loop],
        "coefficient_intervals": [[a, b] for a, b in zip(cb["lower"], cb["upper"], strict=True)],
        "method": cb["method"], "exact": cb["exact"],
        "argmin": cb["argmin"], "argmax": cb["argmax"],
        "note": ("the coefficient box treats the coefficients as independent: it over-bounds "
                 "the family the parameter box produces, so 'not robustly stable' there need "
                 "not mean an unstable plant; box_stable is the answer for the parameters"),
    }
    try:
        ka = kharitonov_analysis(cb["lower"], cb["upper"])
        out.update({"applicable": True, "stable": bool(ka.robustly_stable), "reason": ka.reason,
                    "polynomials": dict(zip(ka.names, ka.polynomials, strict=True)),
                    "hurwitz": dict(zip(ka.names, ka.hurwitz, strict=True)),
                    "test_set": {k: v for k, v in ka.test_set.items() if k != "sign_condition"},
                    "witness": ka.witness})
        ctx.check("kharitonov/roots", ka.hurwitz,
                  [bool(a) for a in ka.roots_agree], "exact Routh verdict vs numpy roots' signs",
                  all(ka.roots_agree), "each Kharitonov polynomial's exact verdict against "
                  "the signs of its numpy roots")
    except InputError as exc:
        ka = None
        out.update({"applicable": False, "stable": False, "reason": str(exc), "polynomials": {},
                    "hurwitz": {}, "test_set": None, "witness": None})

    # the parameter box itself
    if unc:
        pts = _sample_points(pf)

        def func(**kw):
            return ctx.loop_at(kw)

        with _quiet():
            sampled = box_check(func, {k: tuple(float(v) for v in pf.box()[k]) for k in unc},
                                n_dense=pf.analysis.samples, seed=pf.analysis.seed,
                                vectorized=True)
            C = ctx.loop_at(pts)
        # coefficient bounds vs sampled members
        lo, hi = np.array(cb["lower"]), np.array(cb["upper"])
        width = C.shape[1]
        if width != lo.size:
            Cw = np.zeros((C.shape[0], lo.size))
            Cw[:, : min(width, lo.size)] = C[:, : lo.size]
            C = Cw
        tol = 1e-9 * np.maximum(1.0, np.maximum(np.abs(lo), np.abs(hi)))
        inside = bool(np.all(C >= lo - tol) and np.all(C <= hi + tol))
        attained = True
        for k in range(lo.size):
            if not cb["exact"][k]:
                continue
            for which, bound in (("argmin", lo[k]), ("argmax", hi[k])):
                point = cb[which][k]
                v = ctx.loop_at({n: np.asarray([point.get(n, float(pf.box()[n][0]))])
                                 for n in unc})[0]
                v = v[k] if k < v.size else 0.0
                if abs(v - bound) > tol[k] * 10:
                    attained = False
        ctx.check("kharitonov/coefficient-intervals",
                  [[float(a), float(b)] for a, b in zip(lo, hi, strict=True)],
                  [[float(a), float(b)] for a, b in zip(C.min(axis=0), C.max(axis=0),
                                                        strict=True)],
                  "1e-9 relative (to max(1, |bound|)); exact bounds attained at argmin/argmax",
                  inside and attained,
                  f"{C.shape[0]} members of the box (vertices + Sobol, seed {pf.analysis.seed})"
                  " lie inside the coefficient intervals, and every exact bound is the value at "
                  "its argmin/argmax")
        if ka is not None:
            ctx.check("kharitonov/verdict-vs-samples", bool(ka.robustly_stable),
                      bool(sampled.stable), "exact verdicts (implication)",
                      (not ka.robustly_stable) or sampled.stable,
                      "robustly stable (Kharitonov) implies every sampled member is Hurwitz; "
                      "the converse need not hold (over-bounding)")
        # the exact (or best) box verdict
        if len(unc) == 1:
            name = unc[0]
            ra = ctx.routh_in(name)
            box_stable = _inside(ra.stable_intervals, *pf.box()[name])
            method = (f"exact: [{float(pf.box()[name][0]):g}, {float(pf.box()[name][1]):g}] "
                      f"against the Hurwitz intervals of {name} (Routh, exact)")
            independent = True
        else:
            syms = [pf.expressions.symbol(k) for k in unc]
            affine = all(sympy.Poly(c, *syms).total_degree() <= 1 for c in ctx.loop)
            if affine:
                with _quiet():
                    ec = edge_check(lambda **kw: ctx.loop_at(
                        {k: np.asarray([v]) for k, v in kw.items()})[0],
                        {k: tuple(float(v) for v in pf.box()[k]) for k in unc})
                box_stable = bool(ec.stable)
                method = ("edge theorem (the coefficients are affine in the parameters; "
                          "Bialas segment test on every edge)")
                independent = True
            else:
                box_stable = bool(sampled.stable)
                method = (f"sampled: {sampled.n_vertices} vertices + {sampled.n_dense} Sobol "
                          "points (not a proof: the coefficients are not affine in the "
                          "parameters)")
                independent = False
        out.update({
            "box_stable": box_stable, "box_method": method,
            "box_check": {"stable": bool(sampled.stable), "n_vertices": sampled.n_vertices,
                          "n_dense": sampled.n_dense, "seed": sampled.seed,
                          "worst_max_real_part": sampled.worst_max_real_part,
                          "worst_point": sampled.worst_point,
                          "n_unstable": sampled.n_unstable_vertices + sampled.n_unstable_dense,
                          "unstable_points": sampled.unstable_points[:10]},
        })
        if independent:
            ctx.check("kharitonov/box", box_stable, bool(sampled.stable),
                      "exact verdicts", box_stable == bool(sampled.stable),
                      f"{method} vs {sampled.n_vertices} vertices + {sampled.n_dense} Sobol "
                      "points (numpy roots; exact Routh near the axis)")
    else:
        out.update({"box_stable": bool(ctx.nominal_stable),
                    "box_method": "no uncertain parameter: the nominal loop (exact Routh)",
                    "box_check": None})
    return out


# --------------------------------------------------------------------------------------------
# 5. SBL


def _exact_stable(num_high, den_high, Kp, Ki, Kd) -> bool:
    """Exact Routh test of ``s den + num (Kd s^2 + Kp s + Ki)`` (floats taken exactly)."""
    n = [_fraction(x) for x in num_high][::-1]
    d = [_fraction(x) for x in den_high][::-1]
    c = [Fraction(0)] * (max(len(d) + 1, len(n) + 2))
    for k, v in enumerate(d):
        c[k + 1] += v
    for shift, g in ((0, Ki), (1, Kp), (2, Kd)):
        for k, v in enumerate(n):
            c[k + shift] += _fraction(g) * v
    return hurwitz_rational(c)


def _membership_check(ctx, id_, region, plants, note) -> dict:
    """Membership of the design in the drawn region's polygons vs our exact Routh test of every
    loop; the tolerance is the region's stated accuracy (or one grid cell): a disagreement
    counts as agreement only when the exact verdict changes within that distance."""
    Kp, Ki, Kd = ctx.gains
    drawn = getattr(region, "polygon_contains", region.contains)
    inside = bool(np.asarray(drawn(Kp, Ki)))
    exact = all(_exact_stable(n, d, Kp, Ki, Kd) for n, d in plants)
    kp_lo, kp_hi, ki_lo, ki_hi = region.bbox
    dkp = (kp_hi - kp_lo) / (len(region.kp_axis) - 1)  # one grid cell, or the region's
    dki = (ki_hi - ki_lo) / (len(region.ki_axis) - 1)  # stated accuracy if finer
    tol = getattr(region, "tolerance", None)
    if isinstance(tol, dict) and "kp" in tol and "ki" in tol:
        dkp, dki = min(dkp, float(tol["kp"])), min(dki, float(tol["ki"]))
    in_box = kp_lo <= Kp <= kp_hi and ki_lo <= Ki <= ki_hi
    near = any(all(_exact_stable(n, d, Kp + a, Ki + b, Kd) for n, d in plants) != exact
               for a in (-dkp, 0.0, dkp) for b in (-dki, 0.0, dki))
    ctx.check(id_, exact, inside, f"{dkp:.3g} in Kp, {dki:.3g} in Ki (the drawing's accuracy)",
              inside == exact or near,
              note + ("" if in_box else "; the design lies outside the plotted box"))
    out = {"design_inside": inside, "design_stable_exact": exact, "near_boundary": near,
           "design_in_box": in_box}
    if hasattr(region, "polygon_contains"):  # the region's own exact membership
        own = bool(np.asarray(region.contains(Kp, Ki)))
        out["design_inside_exact"] = own
        ctx.check(id_ + "-exact", exact, own, "exact verdicts", own == exact,
                  "the region's exact membership test vs our Routh test of the loop(s)")
    return out


def _region_json(region) -> dict:
    kp_lo, kp_hi, ki_lo, ki_hi = region.bbox
    out = {"bbox": {"kp": [kp_lo, kp_hi], "ki": [ki_lo, ki_hi]},
           "regions": _rings_json(region.polygons, region.clipped),
           "area": float(region.area()) if region.polygons else 0.0,
           "grid": [len(region.kp_axis), len(region.ki_axis)]}
    if hasattr(region, "kp_intervals"):
        out["kp_intervals"] = [[None if math.isinf(a) else float(a),
                                None if math.isinf(b) else float(b)]
                               for a, b in region.kp_intervals]
        out["bounded"] = bool(getattr(region, "bounded", False))
    return out


def _with_point(region_fn, Kp, Ki):
    """The region, recomputed with a box widened to contain ``(Kp, Ki)`` if it is outside."""
    region = region_fn(None, None)
    kp_lo, kp_hi, ki_lo, ki_hi = region.bbox
    if kp_lo <= Kp <= kp_hi and ki_lo <= Ki <= ki_hi:
        return region
    kr = (min(kp_lo, Kp - 0.1 * abs(Kp) - 1e-9), max(kp_hi, Kp + 0.1 * abs(Kp) + 1e-9))
    ir = (min(ki_lo, Ki - 0.1 * abs(Ki) - 1e-9), max(ki_hi, Ki + 0.1 * abs(Ki) + 1e-9))
    return region_fn(kr, ir)


def _sbl(ctx: _Context) -> dict:
    from numeric.kharitonov import IntervalPlant
    from numeric.sbl import common_stable_region, stable_region

    pf = ctx.pf
    Kp, Ki, Kd = ctx.gains
    num, den = pf.as_floats()
    out = {"kd": Kd, "design": {"Kp": Kp, "Ki": Ki}}
    region = _with_point(lambda kr, ir: stable_region(num, den, kd=Kd, kp_range=kr,
                                                      ki_range=ir, resolution=SBL_RESOLUTION),
                         Kp, Ki)
    nominal = _region_json(region)
    idx = _decimate(len(region.w))
    nominal["boundary"] = {"w": _finite_list(region.w[idx]), "kp": _finite_list(region.kp[idx]),
                           "ki": _finite_list(region.ki[idx])}
    nominal.update(_membership_check(ctx, "sbl/nominal-membership", region, [(num, den)],
                                     "the design inside the SBL region's polygons vs the exact "
                                     "Routh test of the nominal loop"))
    out["nominal"] = nominal
    if not pf.box():
        out["kharitonov"] = None
        out["kharitonov_reason"] = "no uncertain parameter: the nominal region is the only one"
        return out
    pe = ctx.pe
    nb = _coefficient_box(list(reversed(pe.num)), pf)
    db = _coefficient_box(list(reversed(pe.den)), pf)
    ip = IntervalPlant(tuple(nb["lower"]), tuple(nb["upper"]), tuple(db["lower"]),
                       tuple(db["upper"]))
    verts = ip.vertices()
    plants = [(np.trim_zeros(np.asarray(n)[::-1], "f").tolist(),
               np.trim_zeros(np.asarray(d)[::-1], "f").tolist()) for _l, n, d in verts]
    common = _with_point(lambda kr, ir: common_stable_region(
        plants, kd=Kd, kp_range=kr, ki_range=ir, resolution=COMMON_RESOLUTION), Kp, Ki)
    kh = _region_json(common)
    kh["plants"] = [{"label": lab, "num": p[0], "den": p[1]}
                    for (lab, _n, _d), p in zip(verts, plants, strict=True)]
    kh["plant_intervals"] = {"num": [[a, b] for a, b in zip(nb["lower"], nb["upper"],
                                                            strict=True)],
                             "den": [[a, b] for a, b in zip(db["lower"], db["upper"],
                                                            strict=True)],
                             "order": "coefficients constant term first",
                             "method": {"num": nb["method"], "den": db["method"]}}
    kh.update(_membership_check(ctx, "sbl/common-membership", common, plants,
                                "the design inside the common region of the Kharitonov plants "
                                "vs the exact Routh test of every one of them"))
    out["kharitonov"] = kh
    return out


# --------------------------------------------------------------------------------------------
# 6. adaptive law


def _adaptive(pf: PlantFile, checks: list) -> dict:
    """The law in the plant's parameters, and its numeric check (appended to ``checks``)."""
    from derive import codegen
    from derive.adaptive import law, sig

    pe = pf.expressions
    try:
        lw = law(list(pe.num), list(pe.den))
    except InputError as exc:
        return {"derived": False, "error": str(exc)}
    out = {"derived": True, "error": None, **lw.to_json()}
    q = lw.order
    ys = [sig("y", k) for k in range(q + 2)]
    is_ = [sig("i", k) for k in range(q + 2)]
    args = [*ys, *is_, *pe.symbols]
    v_terms = sympy.Add.make_args(sympy.expand(lw.denominator))
    arg_docs = {**{y.name: f"d^{k}y/dt^{k}, the plant output's derivative of order {k}"
                   for k, y in enumerate(ys)},
                **{i.name: f"d^{k}i/dt^{k}, the plant input's derivative of order {k}"
                   for k, i in enumerate(is_)},
                **{p.name: f"the plant-file parameter {p.name}" for p in pe.symbols}}
    f = codegen.generate("plant_adaptive_law", {
        "v": lw.denominator, "b0i1": lw.b0 * sig("i", 1),
        "v_scale": sympy.Add(*(sympy.Abs(term) for term in v_terms))}, args,
        doc="Adaptive law (4.14) of a plant file, its trajectory form b0 di/dt and the sum of "
            "the absolute values of its terms (derive/adaptive.py).", arg_docs=arg_docs)
    # plant states and input derivatives; y^(k) from the realisation
    import scipy.signal

    num_n, den_n = pf.plant_at({})
    with _quiet():
        A, B, C, D = scipy.signal.tf2ss(num_n, den_n)
    rng = np.random.default_rng(pf.analysis.seed)
    npts = 32
    X = rng.standard_normal((npts, A.shape[0]))
    I = rng.standard_normal((npts, q + 2))
    Y = np.zeros((npts, q + 2))
    with _quiet():
        Ak = [np.linalg.matrix_power(A, k) for k in range(q + 2)]
        for k in range(q + 2):
            y = (C @ Ak[k] @ X.T).ravel() + D[0, 0] * I[:, k]
            for j in range(k):
                y = y + (C @ Ak[k - 1 - j] @ B)[0, 0] * I[:, j]
            Y[:, k] = y
        vals = [Y[:, k] for k in range(q + 2)] + [I[:, k] for k in range(q + 2)]
        vals += [np.full(npts, float(v)) for v in pf.nominal_values().values()]
        res = f(*vals)
        err = np.abs(res["v"] - res["b0i1"]) / np.maximum(res["v_scale"], 1e-300)
    worst = float(np.max(err)) if np.all(np.isfinite(err)) else math.inf
    checks.append(CrossCheck(
        "adaptive/on-trajectory", {"denominator_is_b0_di": out["denominator_is_b0_di"],
                                   "reduces": out["reduces"]},
        {"worst_relative_difference": worst, "points": npts},
        "1e-10 of the sum of |terms| of v (rounding in the sum)",
        worst <= 1e-10 and out["reduces"] and out["denominator_is_b0_di"],
        "v (4.14) = b0 di/dt, on which (4.13) is the ratio-of-rates rule, at random states of "
        "the nominal plant's realisation (scipy tf2ss; y^(k) = C A^k x + Markov parameters "
        f"times input derivatives) and random input derivatives (seed {pf.analysis.seed})"))
    return out


# --------------------------------------------------------------------------------------------
# 7. step response, indices, margins


def response_grid(pf: PlantFile, T_r) -> tuple[np.ndarray, str]:
    """The simulation grid and how it was chosen.  The step response is ``1 + sum_i r_i e^{p_i
    t}`` (partial fractions of ``T_r(s)/s``, ``r_i = N(p_i)/D'(p_i)`` at the simple poles; our
    own: scipy's ``residue`` merges poles closer than its tolerance): the horizon is where every
    mode of amplitude above :data:`MODE_EPS` has decayed below it (1.2 x), unless the file sets
    one; the step resolves the fastest such mode (``dt <= 1/(40 |p|)``), with at most
    :data:`MAX_SIM_SAMPLES` samples (a coarser step then: ``grid`` says so).  A mode almost
    cancelled by a zero (e.g. the PID zero near a slow closed-loop pole) does not stretch the
    horizon.

    Parameters
    ----------
    pf : PlantFile
        The plant file (its ``[analysis] horizon``, if set).
    T_r : control.TransferFunction
        The closed loop from the reference to the output.

    Returns
    -------
    t : ndarray
        The uniform grid from 0.
    grid : str
        How it was chosen (one line).

    Examples
    --------
    One mode at ``p = -4``: the amplitude-1 mode decays below :data:`MODE_EPS` at
    ``ln(1/MODE_EPS)/4``, and the step is at most ``1/(40 * 4)``.

    >>> import control
    >>> from numeric.plant import from_mapping
    >>> pf = from_mapping({"plant": {"num": "1", "den": "s + a"}, "parameters": {"a": 1}})
    >>> t, grid = response_grid(pf, control.tf([4.0], [1.0, 4.0]))
    >>> horizon = 1.2 * math.log(1 / MODE_EPS) / 4
    >>> bool(t[-1] >= horizon * (1 - 1e-9)), bool(t[1] - t[0] <= 1 / 160)
    (True, True)
    """
    N = np.asarray(T_r.num[0][0], dtype=float)
    D = np.polymul(np.asarray(T_r.den[0][0], dtype=float), [1.0, 0.0])
    with _quiet():
        p = np.roots(D)
        amp = np.abs(np.polyval(N, p) / np.polyval(np.polyder(D), p))  # simple poles
    amp = np.where(np.isfinite(amp), amp, 1.0)  # a (nearly) repeated pole: amplitude 1
    scale = max(1.0, float(np.max(np.abs(p))))
    modes = [(float(a), pi) for a, pi in zip(amp, p, strict=True) if abs(pi) > 1e-12 * scale]
    sig = [(a, pi) for a, pi in modes if a > MODE_EPS and pi.real < 0]
    if not sig:
        sig = [(1.0, pi) for _a, pi in modes if pi.real < 0] or [(1.0, -1.0 + 0j)]
    horizon = pf.analysis.horizon
    how = "[analysis] horizon"
    if horizon is None:
        horizon = 1.2 * max(math.log(max(a, 10 * MODE_EPS) / MODE_EPS) / -pi.real
                            for a, pi in sig)
        how = (f"every mode of amplitude > {MODE_EPS:g} decays below it (x 1.2), from the "
               "partial fractions of T_r(s)/s")
    fastest = max(abs(pi) for _a, pi in sig)
    n = int(min(max(math.ceil(horizon * 40.0 * fastest) + 1, 2001), MAX_SIM_SAMPLES))
    need = horizon * 40.0 * fastest + 1
    how += (f"; {n} samples (dt <= 1/(40 |p|) for the fastest such mode)" if need <= n else
            f"; {n} samples (the cap: dt is {need / n:.3g} x coarser than 1/(40 |p|) for the "
            "fastest such mode)")
    return np.linspace(0.0, float(horizon), n), how


def _own_margins(Ln, Ld) -> dict:
    """GM and PM by our own frequency scan (dense log grid, brentq on the crossings), chosen as
    python-control does (PM: smallest |PM| over gain crossovers; GM: smallest |log GM| over
    phase crossovers on the negative real axis)."""
    import scipy.optimize

    def L(w):
        s = 1j * np.asarray(w, dtype=float)
        return np.polyval(Ln, s) / np.polyval(Ld, s)

    mags = [abs(z) for z in np.concatenate([np.roots(Ln), np.roots(Ld)]) if abs(z) > 0] or [1.0]
    lo, hi = math.log10(min(mags)) - 6, math.log10(max(mags)) + 6
    w = np.logspace(lo, hi, int(400 * (hi - lo)))
    Lw = L(w)
    mag = np.abs(Lw) - 1.0
    pms, gms = [], []
    for i in np.flatnonzero(np.sign(mag[:-1]) * np.sign(mag[1:]) < 0):
        wc = scipy.optimize.brentq(lambda x: abs(L(x)) - 1.0, w[i], w[i + 1], xtol=1e-14,
                                   rtol=1e-14)
        pms.append(float(np.remainder(np.angle(L(wc), deg=True), 360.0) - 180.0))
    im = Lw.imag
    for i in np.flatnonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0):
        wp = scipy.optimize.brentq(lambda x: L(x).imag, w[i], w[i + 1], xtol=1e-14, rtol=1e-14)
        v = L(wp)
        if v.real <= 0:
            gms.append(1.0 / abs(v))
    pm = min(pms, key=abs) if pms else math.inf
    gm = min(gms, key=lambda g: abs(math.log(g))) if gms else math.inf
    gm_db = 20 * math.log10(gm) if math.isfinite(gm) and gm > 0 else math.inf
    return {"pm_deg": pm, "gm_db": gm_db}


def _specs(ctx: _Context) -> dict:
    from numeric.indices import performance_indices, step_error_indices
    from numeric.margins import loop_robustness, pid_loop
    from numeric.simulate import PID, closed_loop_tf, simulate
    from numeric.stepspecs import step_specs

    pf = ctx.pf
    Kp, Ki, Kd = ctx.gains
    num, den = pf.as_floats()
    Ln, Ld = pid_loop(num, den, Kp, Ki, Kd)
    out: dict = {"loop": "nominal plant, ideal PID Kp + Ki/s + Kd s on the error, unit step"}
    try:
        mg = loop_robustness(Ln, Ld)
    except InputError as exc:
        mg = {"error": str(exc)}
    out["margins"] = mg
    if "error" not in mg:
        with _quiet():
            own = _own_margins(Ln, Ld)

        def same(a, b):
            if not (math.isfinite(a) and math.isfinite(b)):
                return a == b
            return abs(a - b) <= 1e-6 * max(1.0, abs(a))

        ctx.check("margins/phase", mg["pm_deg"], own["pm_deg"], "1e-6 deg (relative above 1)",
                  same(mg["pm_deg"], own["pm_deg"]),
                  "numeric.margins (python-control stability_margins) vs our frequency scan")
        ctx.check("margins/gain", mg["gm_db"], own["gm_db"], "1e-6 dB (relative above 1)",
                  same(mg["gm_db"], own["gm_db"]),
                  "numeric.margins (python-control stability_margins) vs our frequency scan")
    if not ctx.nominal_stable:
        out.update({"simulated": False, "reason": "the nominal closed loop is unstable",
                    "step": None, "indices": None})
        return out
    pid = PID(Kp, Ki, Kd)
    with _quiet():
        T_r, _, _ = closed_loop_tf(num, den, pid)
    t, how = response_grid(ctx.pf, T_r)
    T = float(t[-1])
    try:
        sim = simulate((num, den), pid, t)
    except InputError as exc:
        out.update({"simulated": False, "reason": str(exc), "step": None, "indices": None})
        return out
    y, e, u = sim.y[0], sim.e[0], sim.u[0]
    specs = step_specs(t, y, r=1.0, unsettled="nan")
    idx = performance_indices(t, e)
    out.update({
        "simulated": True, "horizon": T, "dt": float(t[1] - t[0]), "grid": how,
        "step": {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                 for k, v in specs.items()},
        "indices": idx,
    })
    k = _decimate(t.size)
    out["response"] = {"t": t[k].tolist(), "y": y[k].tolist(), "u": _finite_list(u[k])}
    import control

    with _quiet():
        dc = float(np.real(control.dcgain(T_r)))
        ref = control.forced_response(T_r, t, np.ones_like(t)).outputs
        ref = np.asarray(ref, dtype=float).ravel()
        diff = float(np.max(np.abs(ref - y))) if np.all(np.isfinite(ref)) else math.inf
    ymax = max(1.0, float(np.max(np.abs(y))))
    ctx.check("specs/simulation", "numeric.simulate (exact discretisation)",
              {"max_abs_difference": diff}, f"{1e-6 * ymax:.3g} absolute (1e-6 of max |y|)",
              diff <= 1e-6 * ymax,
              "the step response against python-control forced_response of the closed-loop "
              "transfer function on the same grid")
    yT = float(y[-1])
    ok = math.isfinite(dc) and abs(yT - dc) <= 0.02 * max(abs(dc), 1e-12)
    ctx.check("specs/final-value", dc, yT, "2 % of the DC gain (the settling band)", ok,
              "closed-loop DC gain T_r(0) (python-control dcgain) vs y(T) of the simulation")
    try:
        with _quiet():
            lyap = step_error_indices(Ln, Ld)
        ise_ok = _rel(lyap["ISE"], idx["ISE"]) <= 1e-3
        ctx.check("specs/ise", lyap["ISE"], idx["ISE"], "1e-3 relative (finite horizon, "
                  "trapezoidal rule)", ise_ok,
                  "ISE (2.32) of the simulated error vs the Lyapunov integral (numeric.indices."
                  "step_error_indices)")
    except InputError as exc:
        out["ise_note"] = str(exc)
    return out


# --------------------------------------------------------------------------------------------
# entry point


def _skipped(reason: str) -> dict:
    return {"skipped": True, "reason": reason}


def analyse(pf: PlantFile) -> PlantAnalysis:
    """The full analysis of the plant file ``pf`` (see the module docstring).

    Parameters
    ----------
    pf : PlantFile
        The plant file.

    Returns
    -------
    PlantAnalysis

    Examples
    --------
    >>> from numeric.plant import from_mapping
    >>> pf = from_mapping({"plant": {"num": "1", "den": "s*(s + a)"}, "parameters": {"a": 1},
    ...                    "controller": {"Kp": 2, "Ki": 1}})
    >>> result = analyse(pf)
    >>> result.cross_checks_agree, PlantAnalysis.from_json(result.to_json()) == result
    (True, True)
    """
    timings: dict[str, float] = {}
    t0 = time.perf_counter()

    def lap(name):
        nonlocal t0
        t1 = time.perf_counter()
        timings[name] = round(t1 - t0, 4)
        t0 = t1

    gains, design = design_gains(pf)
    lap("design")
    warns = list(pf.warnings)
    if gains is None:
        reason = f"no controller: the QRAWCP design failed ({design['error']})"
        warns.append(reason)
        checks: list[CrossCheck] = []
        ad = _adaptive(pf, checks)
        lap("adaptive_law")
        return PlantAnalysis(
            plant=pf.to_json(), design=design, loop_polynomial=_skipped(reason),
            bounds={n: _skipped(reason) for n in pf.analysis.bounds},
            kharitonov=_skipped(reason), sbl=_skipped(reason), adaptive_law=ad,
            specs=_skipped(reason), cross_checks=[c.to_json() for c in checks], warnings=warns,
            timings=timings)
    ctx = _Context(pf, gains)
    _design_checks(ctx, design)
    design["stable"] = bool(ctx.nominal_stable)  # the exact verdict
    if "closed_loop_poles" not in design:
        with _quiet():
            design["closed_loop_poles"] = _pairs(np.roots(
                np.array([float(c) for c in ctx.loop_nominal])[::-1]))
    if not ctx.nominal_stable:
        warns.append("the controller does not stabilise the nominal plant"
                     + (" (this QRAWCP design: weights and rule as in the file)"
                        if design["source"] == "qrawcp" else ""))
    loop = _loop_json(ctx)
    lap("loop")
    bounds = _bounds(ctx)
    lap("bounds")
    kh = _kharitonov(ctx)
    lap("kharitonov")
    sbl = _sbl(ctx)
    lap("sbl")
    ad = _adaptive(pf, ctx.checks)
    lap("adaptive_law")
    specs = _specs(ctx)
    lap("specs")
    return PlantAnalysis(plant=pf.to_json(), design=design, loop_polynomial=loop, bounds=bounds,
                         kharitonov=kh, sbl=sbl, adaptive_law=ad, specs=specs,
                         cross_checks=[c.to_json() for c in ctx.checks], warnings=warns,
                         timings=timings)
