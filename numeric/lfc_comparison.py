"""The comparison controllers of Chapter 6 (Tables 6.2-6.6, Figures 6.5-6.10, 6.13).

The thesis compares its QRAWCP-PID with four published LFC PID tunings but never prints their
gains (ERRATA, Chapter 6):

- Tan [58]: W. Tan, "Unified tuning of PID load frequency controller for power systems via
  IMC", IEEE Trans. Power Systems 25(1), 341-350, 2010 (two-degree-of-freedom IMC, a PID
  approximation of the IMC feedback controller, two tuning parameters).
- Padhan & Majhi [208]: D. G. Padhan, S. Majhi, "A new control scheme for PID load frequency
  controller of single-area and multi-area power systems", ISA Transactions 52(2), 2013
  (direct synthesis).
- Anwar & Pan [59]: M. N. Anwar, S. Pan, "A frequency response model matching method for PID
  controller design for processes with dead-time", ISA Transactions 55, 2015 (Laurent series /
  frequency-response matching of a desired closed loop), applied to LFC.
- Saxena & Hote [190]: S. Saxena, Y. V. Hote, "Load frequency control in power systems via
  internal model control scheme and model-order reduction", IEEE Trans. Power Systems 28(3),
  2013 (IMC-PID on a reduced-order model).

Each method has free design parameters (IMC time constants, desired closed-loop bandwidth,
reduced model) whose values the thesis does not state, and the published derivations were not
available to us in enough detail to regenerate the authors' numbers (a search of the reference
corpus found the abstracts only).  So **no gain set here is `published-method`**: every set is
``origin = "inferred"`` — fitted to the thesis's *own* printed indices of one column
(:data:`INFERENCE_BASIS`: the nominal column of Table 6.4 case 1(a) for the non-reheat plant,
of Table 6.5 case 2(a) for the reheat plant) with :func:`infer_gains`, and then *tested* on the
other columns (the +-50 % plants, the GRC/GDB cases), which the fit never saw.  The ``origin``
field travels with every gain set so that every table can show it.

What the inference shows (Section 6.4.1 study, ``reports/studies/ch6_qrawcp.py``):

- reheat (Table 6.5): the three PIDs fitted to the nominal column regenerate the printed -50 %
  and +50 % columns within about 1 % (with T_R and c kept nominal in those plants), so a plain
  PID with these gains is consistent with everything the thesis prints for case 2(a);
- non-reheat (Table 6.4): the fitted PIDs do *not* regenerate the +-50 % columns (up to a
  factor 3 for Saxena & Hote's +50 %), and no single PID fits all twelve numbers of a row
  within 5 % (a joint fit leaves 5 % for Anwar & Pan / Padhan & Majhi, 17 % for Tan, 28 % for
  Saxena & Hote): the published controllers are not identified by the printed indices;
- four numbers for three gains need not determine the gains uniquely (the reheat Padhan &
  Majhi column has a second local fit with rms residual 1.5e-3): the multi-start order is fixed,
  so the result is deterministic, and the residual is reported with every set.

Our own code: :func:`load_response` evaluates the linear load response of a single-area loop
(ERRATA: ``Δf/ΔP_d = -G_P/(1 + G_G G_T G_P (1/R + C))``) exactly from its poles and residues —
the fit calls it thousands of times and a time-stepping simulator would be 100x slower; it is
cross-checked against :func:`numeric.lfc.simulate_lfc` in the tests.  The fit itself is
:func:`scipy.optimize.least_squares` on the log-ratios of regenerated to printed indices,
multi-started on a fixed grid (deterministic).
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import asdict, dataclass, field

import numpy as np
import scipy.linalg
import scipy.optimize

from derive.errors import InputError
from numeric import lfc
from numeric.validate import finite_real

__all__ = [
    "METHODS", "INFERENCE_BASIS", "INDICES", "GainSet", "load_response", "load_indices",
    "infer_gains", "comparison_gains", "area",
]

#: The four methods: key -> (label used by the thesis's tables, reference, citation).
METHODS = {
    "tan": ("Tan", "[58]", "W. Tan, IEEE Trans. Power Syst. 25(1), 2010 (TDF-IMC PID)"),
    "padhan_majhi": ("Padhan & Majhi", "[208]",
                     "D. G. Padhan, S. Majhi, ISA Trans. 52(2), 2013 (direct synthesis)"),
    "anwar_pan": ("Anwar & Pan", "[59]",
                  "M. N. Anwar, S. Pan, ISA Trans. 55, 2015 (frequency-response matching)"),
    "saxena_hote": ("Saxena & Hote", "[190]",
                    "S. Saxena, Y. V. Hote, IEEE Trans. Power Syst. 28(3), 2013 (IMC + MOR)"),
}

INDICES = ("ISE", "IAE", "ITSE", "ITAE")

#: The printed numbers each inference fits: (model, method) -> artifact, column, and the four
#: indices as printed with their scale (Tables 6.4 and 6.5: ISE, ITSE x1e-6; IAE, ITAE x1e-4).
INFERENCE_BASIS = {
    ("nonreheat", "tan"): ("Table 6.4", "case 1(a), nominal", (177.7, 177.8, 302.6, 348.1)),
    ("nonreheat", "anwar_pan"): ("Table 6.4", "case 1(a), nominal", (28.90, 44.36, 37.80, 61.98)),
    ("nonreheat", "padhan_majhi"): ("Table 6.4", "case 1(a), nominal",
                                    (39.30, 76.63, 56.20, 150.6)),
    ("nonreheat", "saxena_hote"): ("Table 6.4", "case 1(a), nominal",
                                   (35.00, 65.55, 49.20, 117.5)),
    ("reheat", "tan"): ("Table 6.5", "case 2(a), nominal", (62.00, 116.0, 97.90, 309.6)),
    ("reheat", "anwar_pan"): ("Table 6.5", "case 2(a), nominal", (7.100, 40.04, 10.90, 92.65)),
    ("reheat", "padhan_majhi"): ("Table 6.5", "case 2(a), nominal", (20.20, 59.13, 28.80, 140.5)),
}
INDEX_SCALE = {"ISE": 1e-6, "IAE": 1e-4, "ITSE": 1e-6, "ITAE": 1e-4}

#: Conventions of the fit (ERRATA, Chapter 6): 0.01 p.u. step at 1 s, 30 s horizon, time weight
#: from 0, no derivative filter, Δf in Hz.
FIT_CONVENTIONS = {"load": 0.01, "t_load": 1.0, "horizon": 30.0, "dt": 0.005,
                   "derivative_filter": None}


@dataclass(frozen=True)
class GainSet:
    """One comparison PID ``C(s) = Kp + Ki/s + Kd s`` and where it comes from.

    ``origin``: ``"published-method"`` (the cited tuning rule evaluated) or ``"inferred"``
    (fitted to the thesis's printed indices ``basis``; ``fit`` holds the regenerated indices of
    the fitted column and the rms log-residual)."""

    method: str
    model: str
    Kp: float
    Ki: float
    Kd: float
    origin: str
    basis: str
    fit: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.origin not in ("published-method", "inferred"):
            raise InputError("origin must be 'published-method' or 'inferred', "
                             f"not {self.origin!r}")

    @property
    def label(self) -> str:
        return METHODS[self.method][0]

    @property
    def reference(self) -> str:
        return METHODS[self.method][1]

    @property
    def gains(self) -> tuple[float, float, float]:
        return (self.Kp, self.Ki, self.Kd)

    def pid(self, N=None):
        """The gains as a :class:`numeric.simulate.PID` (ideal derivative unless ``N``).

        Parameters
        ----------
        N : float, optional
            The derivative filter's coefficient (the ideal derivative when ``None``).
        """
        from numeric.simulate import PID
        return PID(self.Kp, self.Ki, self.Kd, N=N)

    def to_json(self) -> dict:
        """The gain set as a JSON-ready dict."""
        d = asdict(self)
        d["label"] = self.label
        d["reference"] = self.reference
        return d


# --- the plant data the fit needs -------------------------------------------------------------


def area(model: str = "nonreheat", scale: float = 1.0):
    """Nominal single-area parameters (:func:`numeric.lfc.nominal`), every parameter multiplied
    by ``scale`` (the thesis's +-50 % plants: ``scale = 0.5, 1.5``).

    Parameters
    ----------
    model : str, optional
        ``"nonreheat"`` or ``"reheat"``.
    scale : float, optional
        The factor on every parameter.
    """
    if model not in ("nonreheat", "reheat"):
        raise InputError(f"model must be 'nonreheat' or 'reheat', not {model!r}")
    p = lfc.nominal(model)
    return p.scaled(scale) if scale != 1.0 else p


def _governor_turbine(p, model: str) -> tuple[np.ndarray, np.ndarray]:
    """``G_G G_T`` (num, den), highest power first: ``1/((T_G s+1)(T_T s+1))``, times
    ``(c T_R s + 1)/(T_R s + 1)`` for the reheat turbine ((6.3), ERRATA: ``c T_R s``)."""
    num = np.array([1.0])
    den = np.convolve([p.T_G, 1.0], [p.T_T, 1.0])
    if model == "reheat":
        num = np.array([p.c * p.T_R, 1.0])
        den = np.convolve(den, [p.T_R, 1.0])
    return num, den


def _closed_loop(p, model: str, gains) -> tuple[np.ndarray, np.ndarray]:
    """``Δf(s)/(ΔP_d/s)`` with the step's ``1/s`` cancelled: ``-K_P d_GT / D`` with
    ``D = s d_GT (T_P s + 1) + K_P n_GT (s/R + Kd s^2 + Kp s + Ki)``."""
    Kp, Ki, Kd = (float(g) for g in gains)
    n_gt, d_gt = _governor_turbine(p, model)
    num = -p.K_P * d_gt
    base = np.convolve(np.concatenate([d_gt, [0.0]]), [p.T_P, 1.0])
    ctrl = p.K_P * np.convolve(n_gt, [Kd, Kp + 1.0 / p.R, Ki])
    den = base.copy()
    den[den.size - ctrl.size:] += ctrl
    return num, den


def load_response(p, gains, t, *, model: str = "nonreheat", load: float = 0.01,
                  t_load: float = 1.0) -> np.ndarray:
    """Δf (Hz) of a single-area loop with PID ``gains = (Kp, Ki, Kd)`` (ideal derivative) for a
    load step ``load`` at ``t_load``, on the grid ``t``; exact (poles and residues; our own, see
    the module docstring).  Unstable loops raise :class:`InputError`.

    Parameters
    ----------
    p : AreaParams
        The area's parameters (:func:`area`).
    gains : tuple of float
        ``(Kp, Ki, Kd)``.
    t : array_like
        The time grid (s).
    model : str, optional
        ``"nonreheat"`` or ``"reheat"``.
    load : float, optional
        The load step (p.u.).
    t_load : float, optional
        When the load steps (s).

    Examples
    --------
    The integral action brings the frequency deviation back to zero:

    >>> import numpy as np
    >>> df = load_response(area(), (0.5, 0.5, 0.2), np.linspace(0, 20, 2001))
    >>> round(float(df.min()), 4) < 0, abs(round(float(df[-1]), 6))
    (True, 0.0)
    """
    t = np.asarray(t, dtype=float)
    finite_real(load, "load")
    num, den = _closed_loop(p, model, gains)
    poles = np.roots(den)
    if np.any(poles.real >= 0):
        raise InputError("the closed loop is unstable for these gains")
    tau = np.clip(t - t_load, 0.0, None)
    dp = np.polyder(den)
    sep = np.min(np.abs(poles[:, None] - poles[None, :]) + np.eye(poles.size) * 1e300)
    if sep > 1e-6 * max(1.0, np.max(np.abs(poles))):
        res = np.polyval(num, poles) / np.polyval(dp, poles)
        y = np.zeros_like(t)
        on = t >= t_load
        tau_on = tau[on]
        if tau_on.size:
            step = np.diff(tau_on)
            if tau_on.size > 2 and np.allclose(step, step[0], rtol=1e-9, atol=0.0):
                # uniform grid: e^{p tau_k} = e^{p tau_0} (e^{p h})^k by a running product
                # (complex exp is the bottleneck of the fit; the product's rounding is k eps)
                z = np.broadcast_to(np.exp(poles * step[0]), (tau_on.size - 1, poles.size))
                E = np.vstack([np.ones((1, poles.size)), np.cumprod(z, axis=0)])
                E *= np.exp(poles * tau_on[0])
            else:
                E = np.exp(np.outer(tau_on, poles))
            y[on] = np.real(E @ res)
    else:  # (near-)repeated poles: matrix exponential of a controllable realisation
        n = den.size - 1
        a = den / den[0]
        A = np.zeros((n, n))
        A[:-1, 1:] = np.eye(n - 1)
        A[-1, :] = -a[1:][::-1]
        c = np.zeros(n)
        nn = np.concatenate([np.zeros(n - num.size), num]) / den[0]
        c[:] = nn[::-1]
        y = np.array([c @ scipy.linalg.expm(A * s)[:, -1] for s in tau])
    y = load * y
    y[t < t_load] = 0.0
    return y


def load_indices(p, gains, *, model: str = "nonreheat", conventions: dict | None = None) -> dict:
    """ISE, IAE, ITSE, ITAE (2.32) of :func:`load_response` under :data:`FIT_CONVENTIONS`
    (trapezoidal rule, time weight from 0), in absolute units.

    Parameters
    ----------
    p : AreaParams
        The area's parameters (:func:`area`).
    gains : tuple of float
        ``(Kp, Ki, Kd)``.
    model : str, optional
        ``"nonreheat"`` or ``"reheat"``.
    conventions : dict, optional
        Overrides of :data:`FIT_CONVENTIONS`.
    """
    c = dict(FIT_CONVENTIONS, **(conventions or {}))
    t = np.linspace(0.0, c["horizon"], int(round(c["horizon"] / c["dt"])) + 1)
    y = load_response(p, gains, t, model=model, load=c["load"], t_load=c["t_load"])
    ay = np.abs(y)
    return {"ISE": float(np.trapezoid(y * y, t)), "IAE": float(np.trapezoid(ay, t)),
            "ITSE": float(np.trapezoid(t * y * y, t)), "ITAE": float(np.trapezoid(t * ay, t))}


#: Multi-start grid of the fit (Kp, Ki, Kd), deterministic, the centre first.
START_GRID = tuple(sorted(itertools.product((0.5, 0.1, 2.0), (0.5, 0.1, 2.0), (0.2, 0.02, 1.0)),
                          key=lambda g: sum(abs(np.log(v / c)) for v, c in
                                            zip(g, (0.5, 0.5, 0.2), strict=True))))
#: rms log-residual at which the multi-start stops (0.1 % on average: about the printed digits).
GOOD_FIT = 1e-3


def infer_gains(p, printed, *, model: str = "nonreheat", scale=INDEX_SCALE,
                starts=START_GRID, good=GOOD_FIT) -> tuple[tuple[float, float, float], dict]:
    """Gains ``(Kp, Ki, Kd) > 0`` whose regenerated ISE, IAE, ITSE, ITAE best match ``printed``
    (four numbers as printed, ``value = printed * scale``) in the least-squares sense of the
    log-ratios.  Returns the gains and ``{"regenerated": {...}, "rms_log_residual": r}``.  Four
    numbers for three gains: the residual says how well *any* PID explains the column.  The
    starts are tried in order until one reaches an rms log-residual below ``good``.

    Parameters
    ----------
    p : AreaParams
        The area's parameters (:func:`area`).
    printed : sequence of 4 float
        ISE, IAE, ITSE, ITAE as printed.
    model : str, optional
        ``"nonreheat"`` or ``"reheat"``.
    scale : dict, optional
        The printed scale of each index (``value = printed * scale``).
    starts : sequence of tuple, optional
        The starting gains, tried in order.
    good : float, optional
        The rms log-residual at which the search stops.
    """
    target = np.array([float(v) * scale[k] for v, k in zip(printed, INDICES, strict=True)])
    if np.any(~np.isfinite(target)) or np.any(target <= 0):
        raise InputError("printed indices must be positive numbers")

    def residual(lg):
        try:
            v = load_indices(p, np.exp(lg), model=model)
        except InputError:
            return np.full(4, 10.0)
        return np.log(np.array([v[k] for k in INDICES]) / target)

    best = None
    for x0 in starts:
        r0 = residual(np.log(x0))
        if np.all(r0 == 10.0):
            continue
        sol = scipy.optimize.least_squares(residual, np.log(x0), xtol=1e-10, ftol=1e-10,
                                           gtol=1e-10, max_nfev=300)
        if best is None or sol.cost < best.cost:
            best = sol
        if np.sqrt(np.mean(best.fun ** 2)) < good:
            break
    if best is None:
        raise InputError("no stabilising start for the fit")
    g = tuple(float(v) for v in np.exp(best.x))
    v = load_indices(p, g, model=model)
    return g, {"regenerated": v, "rms_log_residual": float(np.sqrt(np.mean(best.fun ** 2)))}


@functools.cache
def comparison_gains(model: str = "nonreheat") -> dict[str, GainSet]:
    """The comparison gain sets for ``model`` (``"nonreheat"``: all four; ``"reheat"``: Tan,
    Padhan & Majhi, Anwar & Pan, the rows of Table 6.5).  All ``inferred`` (module docstring);
    the two-area study reuses the non-reheat sets per area (the thesis: 'identical to the one
    used for the single area situation').

    Parameters
    ----------
    model : str, optional
        ``"nonreheat"`` or ``"reheat"``.
    """
    if model not in ("nonreheat", "reheat"):
        raise InputError(f"no comparison controllers for model {model!r}")
    p = area(model)
    out = {}
    for (m, method), (artifact, column, printed) in INFERENCE_BASIS.items():
        if m != model:
            continue
        g, fit = infer_gains(p, printed, model=model)
        out[method] = GainSet(method, model, *g, origin="inferred",
                              basis=f"{artifact} {column}: fitted to the printed ISE, IAE, ITSE, "
                                    f"ITAE of {METHODS[method][0]}", fit=fit)
    return out
