"""Worst-case plant selection for LFC, thesis Section 6.3.3 ((6.8)-(6.12), Theorem 6.1).

:func:`worst_case` bounds every coefficient of the thesis's worst-case polynomial (the
droop-closed plant's denominator divided by R, :mod:`derive.worst_case`; with ``gains`` the PID
loop's characteristic polynomial) over a box of the physical parameters, and returns the
coefficient bounds, Theorem 6.1's g3 = δ^{+-} (constant term first), the four Kharitonov
polynomials (6.9)-(6.12) of the coefficient box and their exact (Routh) Hurwitz verdicts.

Bounds.  A coefficient that is monotone in each parameter over the box (decided symbolically by
:func:`derive.worst_case.monotonicity`) attains its minimum and maximum at vertices, which are
picked parameter by parameter: method ``"vertex (monotone)"``, exact.  Otherwise the coefficient
is minimised and maximised by L-BFGS-B (scipy) from every vertex and seeded random starts:
method ``"optimised"`` -- a bound found, not certified.  The LFC coefficients are all monotone.

Boxes.  :data:`THESIS_BOXES` are the intervals printed in Section 6.4.1.2 (Cases 1, 2, 4).  A
``box`` given to :func:`worst_case` overrides them name by name; names it leaves out keep the
thesis's interval, and names the thesis keeps fixed (New England's T_T and R) take ``params``
(default :data:`THESIS_NOMINAL`).  Give ``(v, v)`` to fix a parameter.

Over-bounding: the coefficient box treats the coefficients as independent although they share
the parameters, so "not robustly stable" for the box need not mean an unstable physical plant
(see :mod:`numeric.kharitonov`); :func:`sample_coefficients` gives the coefficients of plants
actually in the box.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
import sympy

from derive import inputs
from derive import worst_case as dw
from derive.errors import InputError
from numeric import kharitonov as nk
from numeric.validate import finite

__all__ = [
    "THESIS_BOXES",
    "THESIS_NOMINAL",
    "WorstCase",
    "full_box",
    "sample_coefficients",
    "thesis_box",
    "worst_case",
]

def _floats(name: str) -> dict[str, float]:
    return {k: float(v) for k, v in inputs.values(name).items()}


_CASE_1 = _floats("lfc_case_1")
_G3 = [float(v) for v in inputs.values("table_6_7")["G3"]]
THESIS_NOMINAL = MappingProxyType({
    # Case 1 (6.4.1.1) and Note 2 (derive/data/inputs.toml); reheat T_R, c at the centres of
    # Case 2's intervals (c: the centre of [0.175, 0.525]).
    "nonreheat": MappingProxyType(_CASE_1),
    "reheat": MappingProxyType({**{k: _CASE_1[k] for k in ("K_P", "T_P", "T_G", "T_T")},
                                **_floats("lfc_reheat_centre"), "R": _CASE_1["R"]}),
    # Table 6.7 row G_3 (area 1) and Case 4's R.
    "newengland": MappingProxyType({**dict(zip(("H", "D", "T_G", "T_T"), _G3, strict=True)),
                                    **_floats("lfc_case_4")}),
})
"""Thesis values used for parameters a box does not vary (and as the ±50 % centre)."""

THESIS_BOXES = MappingProxyType({
    # Section 6.4.1.2, Case 1: ±50 % of the nominal values.
    "nonreheat": MappingProxyType({"K_P": (60.0, 180.0), "T_P": (10.0, 30.0),
                                   "T_G": (0.04, 0.12), "T_T": (0.15, 0.45), "R": (1.2, 3.6)}),
    # Case 2: the same plus T_r and c.
    "reheat": MappingProxyType({"K_P": (60.0, 180.0), "T_P": (10.0, 30.0),
                                "T_G": (0.04, 0.12), "T_T": (0.15, 0.45),
                                "T_R": (2.1, 6.3), "c": (0.175, 0.525), "R": (1.2, 3.6)}),
    # Case 4: H in [26, 34], D in [8, 14], T_G in [0.1, 0.15]; T_T and R fixed.
    "newengland": MappingProxyType({"H": (26.0, 34.0), "D": (8.0, 14.0),
                                    "T_G": (0.1, 0.15)}),
})
"""The parameter intervals printed in Section 6.4.1.2 (names not listed are fixed)."""

_OPT_STARTS = 8


def thesis_box(model: str) -> dict[str, tuple[float, float]]:
    """A copy of the thesis's box for ``model`` (:data:`THESIS_BOXES`).

    Parameters
    ----------
    model : str
        ``"nonreheat"``, ``"reheat"`` or ``"newengland"``.
    """
    return dict(THESIS_BOXES[dw._model(model)])


def _params(model: str, params: Any) -> dict[str, float]:
    names = dw.PARAMETERS[model]
    base = dict(THESIS_NOMINAL[model])
    if params is None:
        return base
    for name in names:
        if isinstance(params, Mapping):
            v = params.get(name)
        else:
            v = getattr(params, name, None)
        if v is not None:
            base[name] = finite(v, f"parameter {name}")
    if isinstance(params, Mapping):
        unknown = sorted(set(params) - set(names))
        if unknown:
            raise InputError(
                f"unknown parameter {unknown[0]!r} for model {model}: use {', '.join(names)}"
            )
    return base


def full_box(model: str, box: Mapping | None = None, params: Any = None
             ) -> dict[str, tuple[float, float]]:
    """Every parameter of ``model`` with its interval: ``box`` entries override the thesis's
    box, the rest keep it, fixed names take ``params`` as ``(v, v)``.  Validated: known names,
    finite numbers, ``lo <= hi``, all values positive (time constants, gains, R, c, H, D).

    Parameters
    ----------
    model : str
        ``"nonreheat"``, ``"reheat"`` or ``"newengland"``.
    box : mapping, optional
        ``{name: (lo, hi)}`` overriding the thesis's box.
    params : mapping or object, optional
        Values for the fixed names.

    Examples
    --------
    >>> full_box("nonreheat", {"R": (2, 3)})["R"]
    (2.0, 3.0)
    """
    model = dw._model(model)
    names = dw.PARAMETERS[model]
    p = _params(model, params)
    out = {k: (p[k], p[k]) for k in names}
    out.update(THESIS_BOXES[model])
    if box is not None:
        if not isinstance(box, Mapping):
            raise InputError("the box must be a mapping {name: (lo, hi)}")
        for name, iv in box.items():
            if name not in names:
                raise InputError(
                    f"unknown parameter {name!r} for model {model}: use {', '.join(names)}"
                )
            try:
                lo, hi = iv
            except (TypeError, ValueError):
                raise InputError(f"the interval of {name} must be a pair (lo, hi)") from None
            out[name] = (finite(lo, f"{name} lower bound"), finite(hi, f"{name} upper bound"))
    for name, (lo, hi) in out.items():
        if lo > hi:
            raise InputError(f"empty interval for {name}: lower {lo:g} > upper {hi:g}")
        if lo <= 0:
            what = "time constant " if name.startswith("T_") else ""
            raise InputError(f"{what}{name} must be positive (got {lo:g})")
    return {k: out[k] for k in names}


@dataclass(frozen=True)
class WorstCase:
    """Coefficient bounds and the worst-case (Theorem 6.1) polynomial.  Every polynomial is
    **constant term first**.  ``method[k]`` says how coefficient k was bounded; ``argmin[k]``
    and ``argmax[k]`` are the parameter values attaining the bounds."""

    model: str
    box: dict
    varied: list
    coefficients: list
    lower: list
    upper: list
    method: list
    argmin: list
    argmax: list
    monotone: list
    g3: list
    g3_pattern: list
    kharitonov: dict
    hurwitz: dict
    robustly_stable: bool
    test_set: dict
    gains: list | None = None
    printed: bool = False
    notes: list = field(default_factory=list)

    @property
    def degree(self) -> int:
        return len(self.lower) - 1

    def to_json(self) -> dict:
        """The result as a JSON-ready dict (floats, names and verdicts)."""
        return {
            "model": self.model,
            "box": {k: list(v) for k, v in self.box.items()},
            "varied": list(self.varied),
            "coefficients": list(self.coefficients),
            "lower": list(self.lower),
            "upper": list(self.upper),
            "method": list(self.method),
            "argmin": [dict(a) for a in self.argmin],
            "argmax": [dict(a) for a in self.argmax],
            "monotone": [dict(m) for m in self.monotone],
            "g3": list(self.g3),
            "g3_pattern": list(self.g3_pattern),
            "kharitonov": {k: list(v) for k, v in self.kharitonov.items()},
            "hurwitz": dict(self.hurwitz),
            "robustly_stable": bool(self.robustly_stable),
            "test_set": dict(self.test_set),
            "gains": None if self.gains is None else list(self.gains),
            "printed": self.printed,
            "order": "coefficients constant term first",
            "notes": list(self.notes),
        }


def _gains(gains) -> tuple[float, float, float]:
    try:
        kp, ki, kd = gains
    except (TypeError, ValueError):
        raise InputError("gains must be three numbers (Kp, Ki, Kd)") from None
    return finite(kp, "Kp"), finite(ki, "Ki"), finite(kd, "Kd")


def _expressions(model: str, gains, printed: bool) -> list[sympy.Expr]:
    if gains is None:
        return list(dw.characteristic_polynomial(model, printed))
    sub = dict(zip(dw.GAIN_SYMBOLS, (sympy.Float(g) for g in _gains(gains)), strict=True))
    return [sympy.cancel(c.subs(sub)) for c in dw.loop_polynomial(model, printed)]


@functools.lru_cache(maxsize=256)
def _compiled(model: str, gains: tuple | None, printed: bool):
    """(expressions, monotonicity, numpy functions) per coefficient (cached: SymPy is slow)."""
    names = list(dw.PARAMETERS[model])
    syms = [dw.SYMBOLS[k] for k in names]
    exprs = _expressions(model, gains, printed)
    monos = tuple(dw.monotonicity(e, names) for e in exprs)
    funcs = tuple(_coefficient_function(syms, e) for e in exprs)
    return tuple(exprs), monos, funcs


#: what each LFC parameter of :data:`derive.worst_case.PARAMETERS` is (the generated
#: functions' argument documentation)
PARAMETER_DOCS = {
    "K_P": "power-system gain K_P (Hz/p.u. MW)", "T_P": "power-system time constant T_P (s)",
    "T_G": "governor time constant T_G (s)", "T_T": "turbine time constant T_T (s)",
    "T_R": "reheat time constant T_R (s)", "c": "reheat fraction c of the turbine power",
    "R": "speed regulation R (Hz/p.u. MW)", "H": "inertia constant H (s)",
    "D": "load damping D (p.u. MW/Hz)",
}


def _coefficient_function(syms, expr):
    """``f(*params) -> ndarray`` of one coefficient (:func:`derive.codegen.generate`)."""
    from derive import codegen

    fn = codegen.generate("worst_case_coefficient", {"c": expr}, syms,
                          doc="One coefficient of the LFC loop polynomial.", cse=False,
                          arg_docs={a.name: PARAMETER_DOCS[a.name] for a in syms})
    return lambda *x: fn(*x)["c"]


def _bound(f, names, box, mono, seed) -> tuple[float, float, dict, dict, str]:
    lo = np.array([box[k][0] for k in names])
    hi = np.array([box[k][1] for k in names])
    if all(m is not None for m in mono.values()):
        xmin = np.where([mono[k] >= 0 for k in names], lo, hi)
        xmax = np.where([mono[k] >= 0 for k in names], hi, lo)
        vmin, vmax = float(f(*xmin)), float(f(*xmax))
        return (vmin, vmax, dict(zip(names, xmin.tolist(), strict=True)),
                dict(zip(names, xmax.tolist(), strict=True)), "vertex (monotone)")
    import scipy.optimize

    free = [i for i in range(len(names)) if hi[i] > lo[i]]
    starts = [np.array(v) for v in itertools.product(*zip(lo, hi, strict=True))][:256]
    rng = np.random.default_rng(seed)
    starts += [lo + (hi - lo) * rng.random(len(names)) for _ in range(_OPT_STARTS)]
    best = {1: (np.inf, None), -1: (np.inf, None)}
    for x0 in starts:
        for sgn in (1, -1):
            def obj(z, sgn=sgn, x0=x0):
                x = x0.copy()
                x[free] = z
                return sgn * float(f(*x))
            if free:
                res = scipy.optimize.minimize(obj, x0[free], method="L-BFGS-B",
                                              bounds=list(zip(lo[free], hi[free], strict=True)))
                val, z = float(res.fun), res.x
            else:
                val, z = obj(np.array([])), np.array([])
            if val < best[sgn][0]:
                x = x0.copy()
                x[free] = z
                best[sgn] = (val, x)
    (vmin, xmin), (nvmax, xmax) = best[1], best[-1]
    return (vmin, -nvmax, dict(zip(names, xmin.tolist(), strict=True)),
            dict(zip(names, xmax.tolist(), strict=True)), "optimised")


def worst_case(model: str, box: Mapping | None = None, params: Any = None, *,
               gains=None, printed: bool = False, seed: int = 0) -> WorstCase:
    """Worst-case polynomial of ``model`` (``nonreheat | reheat | newengland``) over ``box``.

    ``box``: ``{name: (lo, hi)}`` overriding :data:`THESIS_BOXES` (see :func:`full_box`);
    ``params``: values for fixed names (a mapping or an object with attributes such as
    ``numeric.lfc.AreaParams``); ``gains = (Kp, Ki, Kd)``: bound the PID loop's characteristic
    polynomial instead of the plant's; ``printed``: the reheat plant as printed in (6.4)
    (``c T_R + 1``).  Returns :class:`WorstCase` (g3 constant term first).

    Parameters
    ----------
    model : str
        ``"nonreheat"``, ``"reheat"`` or ``"newengland"``.
    box : mapping, optional
        ``{name: (lo, hi)}`` overriding the thesis's box.
    params : mapping or object, optional
        Values for the fixed names.
    gains : tuple, optional
        ``(Kp, Ki, Kd)``: bound the PID loop's polynomial.
    printed : bool, optional
        The reheat plant as printed in (6.4).
    seed : int, optional
        The seed of the optimiser's random starts (for a coefficient whose monotonicity is not
        proved).

    Returns
    -------
    WorstCase

    Examples
    --------
    Theorem 6.1's g3 of the non-reheat plant over the thesis's box, constant term first:

    >>> w = worst_case("nonreheat").to_json()
    >>> [round(c, 3) for c in w["g3"]], w["g3_pattern"], w["robustly_stable"]
    ([151.0, 10.19, 1.906, 1.62], ['u', 'l', 'l', 'u'], False)
    """
    model = dw._model(model)
    if printed and model != "reheat":
        raise InputError("printed= applies to the reheat model only (the c T_R + 1 misprint)")
    fb = full_box(model, box, params)
    names = list(dw.PARAMETERS[model])
    gains = None if gains is None else _gains(gains)
    exprs, monos, funcs = _compiled(model, gains, bool(printed))
    lower, upper, method, amin, amax = [], [], [], [], []
    for k, (mono, f) in enumerate(zip(monos, funcs, strict=True)):
        vmin, vmax, xmin, xmax, how = _bound(f, names, fb, mono, seed + k)
        lower.append(vmin)
        upper.append(vmax)
        method.append(how)
        amin.append(xmin)
        amax.append(xmax)
    notes = []
    if lower[-1] <= 0 <= upper[-1]:
        raise InputError("the leading coefficient's interval reaches 0: the degree would drop")
    polys = nk.kharitonov_polynomials(lower, upper)
    n = len(lower) - 1
    pattern = dw.g3_pattern(n)
    g3 = [upper[j] if p == "u" else lower[j] for j, p in enumerate(pattern)]
    hurwitz = {name: nk.is_hurwitz(c) for name, c in polys.items()}
    hurwitz["g3"] = hurwitz["K3"]
    test_set = nk.reduced_verdict(lower, upper)
    if any(m == "optimised" for m in method):
        notes.append("some coefficients are not provably monotone: their bounds come from "
                     "local optimisation (not certified)")
    return WorstCase(
        model=model, box=fb, varied=[k for k in names if fb[k][1] > fb[k][0]],
        coefficients=[str(e) for e in exprs], lower=lower, upper=upper, method=method,
        argmin=amin, argmax=amax, monotone=[dict(m) for m in monos], g3=g3, g3_pattern=pattern,
        kharitonov={k: v.tolist() for k, v in polys.items()}, hurwitz=hurwitz,
        robustly_stable=all(hurwitz[k] for k in polys), test_set=test_set,
        gains=None if gains is None else list(gains), printed=printed, notes=notes,
    )


def sample_coefficients(model: str, box: Mapping | None = None, params: Any = None, *,
                        n: int = 10_000, seed: int = 0, gains=None,
                        printed: bool = False) -> np.ndarray:
    """Coefficients (constant first) of ``n`` seeded uniform random plants in the box plus all
    vertices: array ``[n + 2^m, degree + 1]`` (for checking bounds against real plants).

    Parameters
    ----------
    model : str
        ``"nonreheat"``, ``"reheat"`` or ``"newengland"``.
    box : mapping, optional
        ``{name: (lo, hi)}`` overriding the thesis's box.
    params : mapping or object, optional
        Values for the fixed names.
    n : int, optional
        The number of random plants.
    seed : int, optional
        The seed of the sample.
    gains : tuple, optional
        ``(Kp, Ki, Kd)``: the PID loop's polynomial instead of the plant's.
    printed : bool, optional
        The reheat plant as printed in (6.4).

    Examples
    --------
    >>> sample_coefficients("nonreheat", n=10).shape   # 10 plants + 2^5 vertices, degree 3
    (42, 4)
    """
    model = dw._model(model)
    fb = full_box(model, box, params)
    names = list(dw.PARAMETERS[model])
    lo = np.array([fb[k][0] for k in names])
    hi = np.array([fb[k][1] for k in names])
    rng = np.random.default_rng(seed)
    pts = lo + (hi - lo) * rng.random((int(n), len(names)))
    verts = np.array(list(itertools.product(*zip(lo, hi, strict=True))))
    pts = np.vstack([pts, verts])
    _, _, funcs = _compiled(model, None if gains is None else _gains(gains), bool(printed))
    cols = []
    for f in funcs:
        cols.append(np.broadcast_to(f(*pts.T), (pts.shape[0],)).astype(float))
    return np.stack(cols, axis=1)
