"""Inverse QRAWCP: the diagonal weights Q (and optionally R) whose design reproduces a printed
gain set (the thesis never states the Q behind most of its gains; ERRATA.md, Chapter 6).

:func:`infer_weights` searches ``q = diag(Q)`` (and ``r`` with ``fit_r``) in log space with
:func:`scipy.optimize.least_squares` (trust-region reflective, box ``bounds`` on every weight)
from several seeded starts (all ones, then uniform in the log box), minimising the relative gain
errors ``(K_design(q, r) - K_printed) / |K_printed|``.  Every start is recorded.  The gain set is
*reproduced* (``exists``) when the best start's largest relative error is below ``tol``
(default 1e-3: printed gains have 4-5 significant digits); otherwise the message gives the best
residual found in the box -- evidence (not proof: a local search) that no diagonal Q exists.

The forward design is :func:`numeric.qrawcp.design` (LQR on the canonical form with
``B = e_n``) with any of its rules, plus one rule of ours, ``"kn"``: the added pole at
``-k_n`` (``L = k_n = c_{n-1} - a_{n-1}``), i.e. the compensating factor ``(s + p_nn/r)``
that the LFC derivation (6.28)-(6.31) uses with the sign of (6.29) corrected (a stable pole; the
s^n coefficient is then not matched).  It is evaluated as ``design(..., lam_rule="value:-k_n")``
after one LQR solve.

Not unique: Q -> closed-loop polynomial is one-to-one (return difference), but the three
gains do not determine the LQR polynomial and the compensating pole: two different diagonal Q
can give the same PID (e.g. 1/((s+1)(s+2)(s+3)), rule ``kn``: Q = diag(e, e^6, e) and
diag(0.5254, 378.33, 4.8316) both give Kp = 46.7559, Ki = 12.3268, Kd = 28.3002, with the added
pole at -1.981 and -2.040).  ``q`` is *a* diagonal Q that reproduces the gains, not *the* one.

Scale: Q and R scaled together leave the LQR gain unchanged, so ``fit_r`` adds freedom only
through the bounds.  Convention: with the plant gain in the input column (``B = b0 e_n``, as
the thesis's (6.14) writes it) the same design has ``R_B = r b0^2``, reported as ``r_b0``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from derive.errors import InputError
from numeric.lqr import canonical_form, lqr
from numeric.qrawcp import _plant, design, parse_rule
from numeric.validate import finite

__all__ = ["InferResult", "design_with_rule", "infer_weights", "DEFAULT_TOL"]

DEFAULT_TOL = 1e-3
_GAIN_NAMES = ("Kp", "Ki", "Kd")


@dataclass(frozen=True)
class InferResult:
    """Best weights found, the gains they give and how close they come."""

    q: list
    r: float
    gains: list
    target: list
    residual: dict
    max_residual: float
    exists: bool
    message: str
    tolerance: float
    lam_rule: str
    bounds: tuple
    fit_r: bool
    r_b0: float
    starts: list = field(default_factory=list)
    design: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        """The result as a JSON-ready dict."""
        return {
            "q": list(self.q), "r": self.r, "gains": list(self.gains),
            "target": list(self.target), "residual": dict(self.residual),
            "max_residual": self.max_residual, "exists": bool(self.exists),
            "message": self.message, "tolerance": self.tolerance, "lam_rule": self.lam_rule,
            "bounds": list(self.bounds), "fit_r": self.fit_r, "r_b0": self.r_b0,
            "starts": [dict(s) for s in self.starts], "design": dict(self.design),
        }


def design_with_rule(num, den, q, r=1.0, lam_rule="coefficient", kd=None, delta=0.0,
                     pi=False):
    """:func:`numeric.qrawcp.design` plus the rule ``"kn"`` (added pole at ``-k_n``, see the
    module docstring).  Returns the :class:`numeric.qrawcp.QrawcpResult`.

    Parameters
    ----------
    num, den : array_like or plant object
        The all-pole plant (``den=None``: one plant object).
    q : array_like
        The diagonal of Q.
    r : float, optional
        R.
    lam_rule : str, optional
        The rule for the compensating pole: a rule of :func:`numeric.qrawcp.design` or ``"kn"``.
    kd : float, optional
        ``K_d`` for the rule ``"kd"``.
    delta : float, optional
        The offset of the rule ``"coefficient"``.
    pi : bool, optional
        The PI design.
    """
    if isinstance(lam_rule, str) and lam_rule.strip().lower() == "kn":
        if pi:
            raise InputError("rule kn is for the PID design, not the PI design")
        if kd is not None or delta:
            raise InputError("rule kn takes neither a given Kd nor a delta")
        _, den_m = _plant(num, den)
        A, B = canonical_form(den_m)
        qv = np.atleast_1d(np.asarray(q, dtype=float))
        if qv.size != A.shape[0]:
            raise InputError(f"q has {qv.size} entries but the plant has order {A.shape[0]}")
        kn = float(lqr(A, B, np.diag(qv), np.array([[float(r)]])).K[0, -1])
        res = design(num, den, q=qv, r=r, lam_rule=f"value:{-kn!r}")
        return dataclasses.replace(res, rule=f"kn (value:{-kn:.6g})")
    return design(num, den, q=q, r=r, lam_rule=lam_rule, kd=kd, delta=delta, pi=pi)


def _fast_forward(b0, den_m, lam_rule, kd, delta, pi):
    """``f(q, r) -> gains`` evaluating the same formulas as :func:`design_with_rule` without
    its validation and reporting (the search calls it thousands of times; the tests check
    that both agree).  ``None`` when the Riccati solve fails."""
    import scipy.linalg

    from numeric.qrawcp import gain_function

    n = den_m.size - 1
    a = den_m[::-1][:n].copy()
    A, B = canonical_form(den_m)
    rule = lam_rule.strip().lower()
    kind, x = ("value", None) if rule == "kn" else parse_rule(lam_rule)
    f = gain_function(n, kind, pi)
    kd_val = 0.0 if kd is None or kind != "kd" else float(kd)

    def gains(q, r):
        try:
            P = scipy.linalg.solve_continuous_are(A, B, np.diag(q), np.array([[r]]))
        except (np.linalg.LinAlgError, ValueError):
            return None
        k = P[-1] / r
        c = a + k
        if rule == "kn":
            L_in = k[-1]
        elif kind == "value":
            L_in = -x
        elif kind == "dominant":
            L_in = -x * float(np.max(np.linalg.eigvals(A - B @ k[None, :]).real))
        else:
            L_in = 0.0
        out = f(*a, *c, b0, L_in, kd_val, delta)
        return np.array([float(out["Kp"]), float(out["Ki"])] if pi else
                        [float(out["Kp"]), float(out["Ki"]), float(out["Kd"])])

    return gains


def _gain_vector(res, pi: bool) -> np.ndarray:
    return np.array([res.Kp, res.Ki] if pi else [res.Kp, res.Ki, res.Kd])


def infer_weights(num, den, gains, *, lam_rule: str = "coefficient", kd: float | None = None,
                  delta: float = 0.0, r: float = 1.0, fit_r: bool = False,
                  bounds=(1e-6, 1e6), starts: int = 12, seed: int = 0,
                  tol: float = DEFAULT_TOL, pi: bool = False) -> InferResult:
    """Search a diagonal ``Q`` (and ``R`` if ``fit_r``) whose QRAWCP design of ``num/den``
    (all-pole, highest power first) with ``lam_rule`` reproduces ``gains = (Kp, Ki, Kd)``
    (``(Kp, Ki)`` with ``pi``).  Rule ``kd`` uses ``kd`` or, when absent, the given Kd (then
    only Kp and Ki are fitted).  ``r`` is R (or its start with ``fit_r``).  See the module
    docstring for the method and the meaning of ``exists``.

    Parameters
    ----------
    num, den : array_like or plant object
        The all-pole plant, highest power first (``den=None``: one plant object).
    gains : sequence of float
        ``(Kp, Ki, Kd)``, or ``(Kp, Ki)`` with ``pi``.
    lam_rule : str, optional
        The rule for the compensating pole (:func:`design_with_rule`).
    kd : float, optional
        ``K_d`` for the rule ``"kd"``.
    delta : float, optional
        The offset of the rule ``"coefficient"``.
    r : float, optional
        R, or its start with ``fit_r``.
    fit_r : bool, optional
        Fit R too.
    bounds : tuple of float, optional
        The box of each weight.
    starts : int, optional
        The number of seeded starts.
    seed : int, optional
        The seed of the starts.
    tol : float, optional
        The relative gain error under which a design counts as reproducing ``gains``.
    pi : bool, optional
        The PI design.

    Returns
    -------
    InferResult

    Examples
    --------
    The gains of a design with ``Q = diag(1, 4, 9)`` are reproduced by the search:

    >>> d = design_with_rule([2], [1, 3, 2, 0], [1.0, 4.0, 9.0], lam_rule="kn")
    >>> res = infer_weights([2], [1, 3, 2, 0], (d.Kp, d.Ki, d.Kd), lam_rule="kn", starts=1)
    >>> res.exists, [round(q, 4) for q in res.q]
    (True, [1.0, 4.0, 9.0])
    """
    import scipy.optimize

    b0, den_m = _plant(num, den)
    n = den_m.size - 1
    try:
        target = np.array([finite(g, "gain") for g in gains], dtype=float)
    except TypeError:
        raise InputError("gains must be a list of numbers Kp,Ki,Kd") from None
    want = 2 if pi else 3
    if target.size != want:
        raise InputError(f"give {want} gains ({', '.join(_GAIN_NAMES[:want])}), got {target.size}")
    rule = lam_rule.strip().lower() if isinstance(lam_rule, str) else lam_rule
    if rule != "kn":
        try:
            kind, _ = parse_rule(lam_rule)
        except InputError as exc:
            raise InputError(f"{exc} (or kn: the added pole at -k_n)") from None
        if kind == "kd" and not pi and kd is None:
            kd = float(target[2])
    r = finite(r, "r")
    if r <= 0:
        raise InputError("R must be positive")
    delta = finite(delta, "delta")
    tol = finite(tol, "tol")
    if tol <= 0:
        raise InputError(f"tol must be positive (got {tol:g})")
    try:
        qlo, qhi = (finite(b, "bound") for b in bounds)
    except (TypeError, ValueError):
        raise InputError("bounds must be a pair (lo, hi)") from None
    if not 0 < qlo < qhi:
        raise InputError(f"bounds must satisfy 0 < lo < hi (got {qlo:g}, {qhi:g})")
    starts = int(starts)
    if starts < 1:
        raise InputError("starts must be >= 1")
    # fail early (one line) on a rule that does not fit the plant
    design_with_rule(num, den, np.ones(n), r, lam_rule, kd, delta, pi)

    fitted = np.abs(target) > 0
    if rule == "kd" and not pi:
        fitted[2] = False  # Kd is an input of that rule, not a result
    scale = np.where(fitted, np.maximum(np.abs(target), 1e-300), 1.0)
    m = n + (1 if fit_r else 0)
    lb, ub = np.full(m, math.log(qlo)), np.full(m, math.log(qhi))
    if fit_r:
        lb[-1], ub[-1] = math.log(qlo), math.log(qhi)
    big = 1e6

    def unpack(x):
        q = np.exp(x[:n])
        rr = float(np.exp(x[n])) if fit_r else r
        return q, rr

    fast = _fast_forward(b0, den_m, lam_rule, kd, delta, pi)

    def forward(x):
        q, rr = unpack(x)
        g = fast(q, rr)
        return g if g is not None and np.all(np.isfinite(g)) else None

    def resid(x):
        g = forward(x)
        if g is None:
            return np.full(target.size, big)
        return np.where(fitted, (g - target) / scale, 0.0)

    rng = np.random.default_rng(seed)
    x0s = [np.clip(np.concatenate([np.zeros(n), [math.log(r)] if fit_r else []]), lb, ub)]
    x0s += [lb + (ub - lb) * rng.random(m) for _ in range(starts - 1)]
    records, best = [], None
    for i, x0 in enumerate(x0s):
        try:
            sol = scipy.optimize.least_squares(resid, x0, bounds=(lb, ub), method="trf",
                                               x_scale=1.0, xtol=1e-14, ftol=1e-14,
                                               gtol=1e-14, max_nfev=400)
            x, err = sol.x, float(np.max(np.abs(resid(sol.x))))
            status = int(sol.status)
        except (ValueError, np.linalg.LinAlgError):  # pragma: no cover - defensive
            x, err, status = x0, float("inf"), -99
        q, rr = unpack(x)
        records.append({"start": i, "q0": np.exp(x0[:n]).tolist(), "q": q.tolist(), "r": rr,
                        "max_residual": err, "status": status})
        if best is None or err < best[1]:
            best = (x, err)
        if err < tol * 1e-3:  # converged to (numerically) exact: no need for more starts
            break
    x, err = best
    q, rr = unpack(x)
    try:
        res = design_with_rule(num, den, q, rr, lam_rule, kd, delta, pi)
    except (InputError, np.linalg.LinAlgError, ValueError, ArithmeticError):
        res = None
    if res is None or not np.all(np.isfinite(_gain_vector(res, pi))):
        return InferResult(
            q=q.tolist(), r=rr, gains=[float("nan")] * target.size, target=target.tolist(),
            residual={k: float("inf") for k in _GAIN_NAMES[:target.size]},
            max_residual=float("inf"), exists=False,
            message="no start gave a valid design in the box", tolerance=tol,
            lam_rule=str(lam_rule), bounds=(qlo, qhi), fit_r=fit_r, r_b0=rr * b0**2,
            starts=records)
    g = _gain_vector(res, pi)
    rel = np.where(fitted, (g - target) / scale, 0.0)
    residual = {k: float(v) for k, v in zip(_GAIN_NAMES, rel, strict=False)}
    err = float(np.max(np.abs(rel)))
    exists = err < tol
    at_bound = [i for i in range(n) if abs(x[i] - lb[i]) < 1e-6 or abs(x[i] - ub[i]) < 1e-6]
    qtxt = ", ".join(f"{v:.6g}" for v in q)
    if exists:
        message = (f"reproduced: Q = diag({qtxt}), R = {rr:.6g} gives the gains within "
                   f"{err:.2g} relative (tolerance {tol:g}; {len(records)} start(s))")
    else:
        fitted_txt = ", fitted" if fit_r else ""
        message = (f"no diagonal Q in [{qlo:g}, {qhi:g}]^{n} (R = {rr:g}{fitted_txt})"
                   f" reproduces the gains with rule {lam_rule}: the best of {len(records)} "
                   f"seeded starts leaves a relative residual {err:.3g} > {tol:g} at "
                   f"Q = diag({qtxt})")
        if at_bound:
            message += f" (weights {', '.join(f'q{i + 1}' for i in at_bound)} at the box edge)"
    return InferResult(
        q=q.tolist(), r=rr, gains=g.tolist(), target=target.tolist(), residual=residual,
        max_residual=err, exists=bool(exists), message=message, tolerance=tol,
        lam_rule=str(lam_rule), bounds=(qlo, qhi), fit_r=bool(fit_r), r_b0=rr * b0**2,
        starts=records, design=res.to_json())
