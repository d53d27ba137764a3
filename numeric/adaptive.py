"""Adaptive mixing of k candidate controllers by online gradient descent (Chapter 4, 5.5.2-5.5.3).

Our own code: no library simulates the thesis's adaptive control logic (a weighted sum of
candidate controllers whose weights follow a ratio-of-rates gradient), so this module writes it.

API
---
``simulate_adaptive(plants, candidates, t, *, alpha=1.0, w0=1.0, eps=1e-6, clip=None,
policy="raw", median_window=5, flat_eps=0.5, damping=0.9,
reference=1.0, input_disturbance=0.0, input_gain=1.0, input_delay=0, noise=None)
-> AdaptiveResult``

* ``plants``: one ``(num, den)`` (strictly proper) or a list of B of them;
* ``candidates``: a list of k controllers (shared by every case) or a list of B such lists;
  a controller is a :class:`numeric.simulate.PID` or a proper LTI ``(num, den)`` acting on e;
* ``t``: uniform grid; its step is the controller sample time (one weight update per sample,
  the thesis's 1 ms); ``alpha`` learning rate (0 = the fixed-sum baseline), ``w0`` initial
  weights (scalar, [k] or [B, k]; the thesis's implied default is all 1);
* ``eps``: regularisation of the ratio ``x / y`` computed as ``x y / (y^2 + eps^2)``;
* ``clip``: ``None`` or ``(w_min, w_max)`` weight guard;
* ``policy``: ``"raw"`` (4.8)/(4.13) or ``"modified"`` (Section 4.4, below);
* ``median_window`` (samples; the thesis does not give it), ``flat_eps`` (the ε of (4.60), in
  (0, 1)), ``damping`` (ρ in [0, 1]; 1 = undamped (4.60), which never decays) - modified only;
* ``reference``: scalar, [nt], [B, nt] or a callable of t, linear between samples and switched
  on at ``t[0]`` (as :func:`numeric.simulate.simulate`: a nonzero ``r[0]`` through an ideal
  derivative on the error is the kick ``Kd r[0] δ(t)``); ``input_disturbance``: the same
  shapes, held over each sample (noise, steps on the grid); ``input_gain`` scalar or [B];
  ``input_delay`` whole samples, int or [B];
* ``noise``: ``None`` or ``dict(power=0.01, sample_time=1e-3, seeds=[...])``: one case per
  seed of :func:`band_limited_white_noise` added to ``input_disturbance`` (recorded in
  ``settings["noise"]``; the thesis's MATLAB noise cannot be matched: compare statistics).

``simulate_adaptive_cips_designs(designs, t, *, model="thesis", ...)``: the same with whole
two-loop designs as the candidates (the reading of 5.5.2.4 and (5.163)).

``simulate_adaptive_cips(C1, C2, t, *, params=None, set="exact", theta0=0.1, x0=0.0,
cost=(2, 2), kick=False, <the same policy/case keywords>)``: the two-loop CIPS of 5.5.2.3
(candidates ``u1 = -C1[e_x]``, ``u2 = C2[e_θ]``, one force input); ``y``, ``e`` [B, 2, nt];
``input_delay`` in whole samples here too (``numeric.cips`` takes seconds).

``simulate_adaptive_mimo(A, B, C, candidates, t, *, measure, cost=None, E=None,
disturbance=0.0, reference=0.0, x0=None, alpha=1.0, w0=1.0, eps=1e-6, clip=None,
policy="raw", median_window=5, flat_eps=0.5, damping=0.9)``: a plant with m inputs (one per
area): candidate n in area j acts on input j, ``U_j = sum_n w_n u_{n,j}`` with global weights,
``g_n = sum_j u_{n,j} (d e_inst,j/dt)/(dU_j/dt)``; exogenous inputs through ``E`` (held over a
sample); ``y``, ``e`` [B, ny, nt], ``i``, ``p`` [B, m, nt], ``u`` [B, k, m, nt].

``simulate_adaptive_lfc(params, candidates, t, *, feedback="ace", load=0.01, t_load=1.0,
<policy keywords>)``: Section 6.4.2 Case 3 -- the multi-area LFC plant
:func:`lfc_state_space` (the equations of :mod:`numeric.lfc`) with ``u_{n,i} = C_n[-ACE_i]``
and the cost (6.37) summed over the areas' Δf.  The loads enter through the power-system
inputs (``E``, held over a sample: a load step on a grid point is exact), not through the
reference (the reference trick of ``reports/studies/ch6_adaptive.py``, r = -(load response with
no controller), is exact only as far as r is linear between samples).

``AdaptiveResult``: ``t`` [nt], ``y``, ``i`` (mixed controller output), ``p`` (plant input),
``e`` [B, nt], ``u`` [B, k, nt] (candidates' outputs), ``w`` [B, k, nt] (weights used at each
sample), ``discarded`` [B] (non-finite updates skipped), ``diverged_at`` [B] (first sample with
a non-finite output, -1 if none), ``settings`` (dict).

``band_limited_white_noise(t, power, sample_time, seed)`` -> [nt] (Simulink convention: a
Gaussian of variance ``power / sample_time`` held for ``sample_time``).

Model (continuous loop, weights held over a sample)
---------------------------------------------------
The loop is continuous, as (4.1) ``i(t) = w^T u(t)``: plant and controllers run continuously
and only the weights are sampled -- updated at each sample ``t_n`` and held until ``t_{n+1}``.
Over a sample the loop is therefore LTI and is stepped exactly, by the matrix exponential of
the closed loop with the weights ``w_n`` (recomputed when the weights change), and every
candidate is realised by :func:`numeric.simulate.pid_realisation`, the realisation
:func:`numeric.simulate.simulate` closes its loop with.  Plant input ``p(t) = g i(t - d dt) +
d_i`` (input gain g, delay of d whole samples, input disturbance held over a sample).  So with
``alpha = 0`` one candidate *is* that PID's loop and several candidates the loop of their
weighted sum: equal to :func:`numeric.simulate.simulate`, :func:`numeric.cips.simulate_two_loop`
and :func:`numeric.lfc.simulate_lfc` to rounding, for every controller form (ideal or
filtered derivative, on the error or on the measurement; tests/test_adaptive_reduction.py).

* Ideal derivative: ``dy/dt = C A x + C B p`` from the state; with ``C B != 0`` (relative
  degree 1) ``i`` and ``di/dt`` are algebraic and solved exactly.  On the error it sees
  ``dr/dt`` (the slope of r between samples) and the switch-on ``r[0]`` at ``t[0]``: the
  impulse ``Kd r[0] δ(t)`` is applied as the exact state jump ``x += B area`` (the area
  solved with the algebraic loop), as numeric.simulate does (the derivative kick).
* Delay ``d >= 1``: ``i(t - d dt)`` enters as a signal linear over each step between the
  delayed samples (the right limit ``i(t_{n-d})`` and the left limit at ``t_{n-d+1}``, where the
  weights jump), the convention of numeric.cips's delay buffer (equal to it at alpha = 0);
  an impulse of i reaches the plant d samples later.
* Balancing: the state is kept in the coordinates that balance the first sample's closed
  loop (:func:`numeric.simulate.expm_scaling`); the per-sample exponentials use
  :func:`numeric.simulate.expm_taylor`, recomputed only for the cases whose weights changed
  (in a batch without delays that has fixed members (alpha = 0): also where expm_taylor's
  degree or scaling power for the batch changed, with the plan of the whole batch, so that
  every exponential is the one of the whole batch, bit for bit:
  :func:`numeric.simulate.expm_taylor_plan`).
* A batch is padded to one layout (largest plant order, delay columns if any case has a
  delay), so a batch member equals its single run to rounding, bitwise only for the same
  layout; the law amplifies rounding where di/dt passes near 0 (below).
* Controllers with output saturation are not supported (InputError).

Weight update (ERRATA: every printed law is the same rule)::

    e_inst = (r - y)^2 / 2,   d e_inst/dt = (y - r) dy/dt,
    g_n = u_n (d e_inst/dt) / (di/dt),   w_n <- w_n - alpha g_n,

with ``dy/dt = C A x + C B p`` from the state-space model (never differenced) and ``di/dt =
sum_n w_n du_n/dt`` from the controllers' state-space models (what the law sees: the mixed
controller signal, the weights frozen over a sample).  ``(4.13)``: b0 dy/dt (y-r) u_n / v with
``v = b0 di/dt`` on trajectories (4.14).  An update that is not finite is discarded for that
case (counted in ``discarded``); the weight guard ``clip`` is applied after the update.

Modified policy (Section 4.4, 5.5.3)
------------------------------------
(4.60) ``w(t+1) = (2-ε) w(t) + (2ε-1) w(t-1) - ε w(t-2)`` is, in increments
``Δ(t) = w(t) - w(t-1)``, ``Δ(t+1) = (1-ε) Δ(t) + ε Δ(t-1)``: characteristic roots 1 and -ε,
so the increments converge to a nonzero constant and never decay (the weights drift linearly),
and it has no gradient term (ERRATA).  We therefore use (our reading, a damped heavy-ball form)::

    Δ(t+1) = -α median(g(t-W+1..t)) + ρ [(1-ε) Δ(t) + ε Δ(t-1)],   w(t+1) = w(t) + Δ(t+1)

with the gradient median-filtered over ``W = median_window`` samples (fewer at the start) and
ρ = ``damping`` < 1 making the flat-spot recursion stable (roots of
``λ^2 - ρ(1-ε) λ - ρε``: inside the unit circle iff ρ < 1, for ε in (0, 1)).  Δ is the increment
actually applied (after the guard).  :func:`flat_spot_increments` iterates the recursion alone.

Findings (tests/test_adaptive.py, tests/test_adaptive_reduction.py)
--------------------------------------------------------------------
* Until issue 10 item 5 the mixed output was sampled and held (and the reference held), so an
  ideal derivative on the error never saw the reference step and acted like one on the
  measurement: on a DC motor position loop y was 0.43 off at every dt; a filtered derivative
  was O(dt) off.  Now alpha = 0 is the fixed loop to rounding, also for the two-area LFC
  (Case 3); with one input :func:`simulate_adaptive_mimo` equals :func:`simulate_adaptive` to
  rounding (the law amplifies rounding where di/dt passes near 0, so long adaptive runs of
  the two may separate).
* In closed loop the rate ratio ``dy/dt / (di/dt)`` is not the plant's sensitivity: with
  proportional candidates ``i = K e`` it is exactly ``-1/K`` (wrong sign), so the raw law
  shrinks the weights while ``y < r``; with integral candidates it has the plant's sign and
  the weights grow, reducing the error early.
* The raw law is ill-conditioned where di/dt passes near 0 (one gradient up to
  |d e_inst/dt| / (2 eps)): with the implied default α = 1 on a second-order plant with noise
  its weights reach |w| ~ 10^2-10^4 and it diverges on rare seeds only (1 of 48, and not
  robustly: a 1e-13 change of the input removes it; the former sampled-and-held model
  diverged on 7 of the 48: high gains destabilise a held loop).  The modified policy
  (W = 5, ε = 0.5, ρ = 0.9) stayed bounded on all those seeds, but not in general: on the
  CIPS (loops reading, α = 1, noise seeds 0-3) the raw law diverges on 2 of 4 seeds and the
  modified policy leaves the linear model's range (|x|, |θ| up to 50 in 10 s); a weight guard
  [0.5, 2] keeps both within 0.3 (measured).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from derive.errors import InputError
from numeric.plant_input import as_num_den, is_plant
from numeric.response import Response
from numeric.simulate import (
    PID,
    PIDBlock,
    expm_scaling,
    expm_taylor,
    expm_taylor_plan,
    pid_realisation,
    plant_realisation,
    signal_slopes,
)
from numeric.validate import coefficients, uniform_grid

__all__ = ["AdaptiveResult", "simulate_adaptive", "simulate_adaptive_cips",
           "simulate_adaptive_cips_designs", "simulate_adaptive_mimo", "simulate_adaptive_lfc",
           "lfc_state_space", "band_limited_white_noise", "flat_spot_increments"]

_POLICIES = ("raw", "modified")
_MODEL = ("continuous loop, weights held over a sample; numeric.simulate's PID realisation "
          "and exact discretisation (expm); reference linear between samples, switched on at "
          "t[0]; disturbances held over a sample")


@dataclass
class AdaptiveResult(Response):
    """Result of :func:`simulate_adaptive` (shapes in the module docstring); a
    :class:`numeric.response.Response` whose divergence is ``diverged_at`` (a sample, -1)."""

    t: np.ndarray
    y: np.ndarray
    i: np.ndarray
    p: np.ndarray
    e: np.ndarray
    u: np.ndarray
    w: np.ndarray
    discarded: np.ndarray
    diverged_at: np.ndarray
    settings: dict = field(default_factory=dict)

    SIGNALS = ("y", "i", "p", "e", "u", "w")
    OUTPUTS = ("y",)
    INPUTS = ("p",)

    def _divergence_index(self):
        return np.asarray(self.diverged_at, dtype=int).reshape(-1)


def band_limited_white_noise(t, power: float = 0.01, sample_time: float = 1e-3,
                             seed: int = 23341) -> np.ndarray:
    """Seeded band-limited white noise on the grid ``t`` (Simulink's block convention):
    a Gaussian of variance ``power / sample_time`` held constant for ``sample_time``.

    The thesis's generator (MATLAB, seed 23341) cannot be reproduced; compare statistics over
    seeds (ERRATA).  numpy's ``default_rng(seed)`` is used.

    Parameters
    ----------
    t : array_like
        The time grid.
    power : float, optional
        The noise power (Simulink's "noise power").
    sample_time : float, optional
        How long each value is held.
    seed : int, optional
        The seed of ``numpy.random.default_rng``.

    Examples
    --------
    >>> t = np.arange(0.0, 1.0, 1e-3)
    >>> n = band_limited_white_noise(t, power=0.01, sample_time=1e-2, seed=1)
    >>> len(set(n[:10].tolist())), bool(n[9] != n[10])     # held for 10 samples
    (1, True)
    >>> bool(np.array_equal(n, band_limited_white_noise(t, 0.01, 1e-2, seed=1)))
    True
    """
    t = np.asarray(t, dtype=float)
    if not (np.isfinite(power) and power >= 0):
        raise InputError(f"noise power must be finite and >= 0, got {power!r}")
    if not (np.isfinite(sample_time) and sample_time > 0):
        raise InputError(f"noise sample time must be positive, got {sample_time!r}")
    idx = np.floor((t - t[0]) / sample_time + 1e-9).astype(int)
    rng = np.random.default_rng(int(seed))
    vals = rng.standard_normal(int(idx.max()) + 1) * np.sqrt(power / sample_time)
    return vals[idx]


def flat_spot_increments(d_now, d_prev, steps: int, flat_eps: float = 0.5,
                         damping: float = 1.0) -> np.ndarray:
    """Iterate the flat-spot recursion (4.60) in increment form,
    ``Δ(t+1) = ρ [(1-ε) Δ(t) + ε Δ(t-1)]`` (ρ = ``damping``; ρ = 1 is (4.60) as printed),
    from ``Δ(0) = d_now``, ``Δ(-1) = d_prev``; returns ``[steps + 1, ...]`` starting at d_now.

    Parameters
    ----------
    d_now, d_prev : float or array_like
        The increments ``Δ(0)``, ``Δ(-1)``.
    steps : int
        How many steps to iterate.
    flat_eps : float, optional
        The ε of (4.60), in (0, 1).
    damping : float, optional
        ρ in [0, 1] (1: (4.60) as printed).

    Examples
    --------
    Undamped, ``Δ(t+1) + ε Δ(t)`` is invariant, so the increments tend to
    ``(d_now + ε d_prev)/(1 + ε)`` (2/3 here), not to 0; with ρ = 0.9 they decay:

    >>> d = flat_spot_increments(1.0, 0.0, 200, flat_eps=0.5, damping=1.0)
    >>> d[:4].tolist(), round(float(d[-1]), 12)
    ([1.0, 0.5, 0.75, 0.625], 0.666666666667)
    >>> bool(abs(flat_spot_increments(1.0, 0.0, 200, 0.5, damping=0.9)[-1]) < 1e-5)
    True
    """
    out = [np.asarray(d_now, float)]
    prev = np.asarray(d_prev, float)
    for _ in range(int(steps)):
        nxt = damping * ((1.0 - flat_eps) * out[-1] + flat_eps * prev)
        prev = out[-1]
        out.append(nxt)
    return np.array(out)


# ------------------------------------------------------------------------------ controllers
def _ctrl(c) -> PIDBlock:
    """Candidate ``c`` as a :class:`numeric.simulate.PIDBlock`: a PID through
    :func:`numeric.simulate.pid_realisation` (the one realisation of every PID form, the one
    :func:`numeric.simulate.simulate` closes its loop with), a proper ``(num, den)`` acting on
    e through its controllable canonical form (``plant_realisation``)."""
    if isinstance(c, PID):
        if c.saturated:
            raise InputError("candidate controllers with output saturation are not supported")
        return _observable(pid_realisation(c))
    if _is_pair(c):
        num = coefficients(c[0], "controller numerator")
        den = coefficients(c[1], "controller denominator")
        if not np.any(den):
            raise InputError("controller denominator is zero")
        if num.size > den.size:
            raise InputError("controller is improper; use a PID with an ideal derivative")
        A, Bm, C, D = plant_realisation(num, den)
        m = A.shape[0]
        return PIDBlock(A, Bm[:, 0].copy(), np.zeros(m), C[0].copy(), float(D), 0.0, 0.0, False)
    raise InputError("a candidate controller must be a numeric.simulate.PID or (num, den)")


def _observable(blk: PIDBlock) -> PIDBlock:
    """``blk`` without the states that reach neither its output nor another state (a PID's
    integrator when Ki = 0): the same controller with fewer states, and a zero PID (an absent
    loop of a design) adds none."""
    n = blk.Ac.shape[0]
    keep = [j for j in range(n)
            if blk.cc[j] != 0.0 or np.any(np.delete(blk.Ac[:, j], j) != 0.0)]
    if len(keep) == n:
        return blk
    return PIDBlock(blk.Ac[np.ix_(keep, keep)], blk.be[keep], blk.bq[keep], blk.cc[keep],
                    blk.de, blk.dq, blk.dd, blk.measurement)


@dataclass(frozen=True)
class _Layout:
    """Columns of the augmented vector ``a = [X (M), r (ny), d (nd), v (nv), dr/dt (ny),
    dv/dt (nv)]``: the states, the references (linear between samples, as in
    :func:`numeric.simulate.simulate`), the inputs held over a sample and the delayed mixed
    signals (linear between samples; ``nv = m`` when some case has an input delay, else 0),
    and the slopes of the linear ones (constant over a step: ``expm(G dt) a(t_n)`` is exact)."""

    M: int
    ny: int
    nd: int
    nv: int

    @property
    def W(self) -> int:
        return self.M + 2 * self.ny + self.nd + 2 * self.nv

    @property
    def r(self) -> int:
        return self.M

    @property
    def d(self) -> int:
        return self.M + self.ny

    @property
    def v(self) -> int:
        return self.M + self.ny + self.nd

    @property
    def rd(self) -> int:
        return self.v + self.nv

    @property
    def vd(self) -> int:
        return self.rd + self.ny


@dataclass
class _Case:
    """One case as affine rows over the augmented vector ``a`` (:class:`_Layout`) and the plant
    input ``p`` [m]: ``a' = G0 a + bp p`` (plant, controller states, signals), ``y = cy a``,
    unit outputs ``u = Ua a + up p`` (an ideal derivative makes u depend on p through dy/dt,
    and on dr/dt), ``fd a``: the held inputs added to the plant input."""

    G0: np.ndarray  # [W, W]
    bp: np.ndarray  # [W, m]
    cy: np.ndarray  # [ny, W]
    Ua: np.ndarray  # [nu, W]
    up: np.ndarray  # [nu, m]
    fd: np.ndarray  # [m, W]
    X0: np.ndarray  # [M]


def _plant_ss(plant):
    """State space of one SISO plant: any form :func:`numeric.plant_input.as_num_den` takes
    (``(num, den)``, strings, a python-control system, a plant file object)."""
    num, den = as_num_den(plant)
    A, Bm, C, D = plant_realisation(num, den)
    if D != 0.0 or A.shape[0] == 0:
        raise InputError("the plant must be strictly proper (numerator degree < denominator)")
    return A, Bm, C


def _assemble(A, Bp, C, E, units, lay: _Layout, *, direct=None, x0=None, r0=None) -> _Case:
    """The rows of one case (every entry point builds its loop here): plant ``x' = A x + Bp p
    + E d``, ``y = C x`` (strictly proper); controller unit q = ``(block, ch, sg)`` is
    ``u_q = sg C_q[e_ch]``, ``e = r - y``, its derivative source ``q = e_ch`` or ``-y_ch``
    (``dq/dt = dr_ch/dt - dy_ch/dt`` or ``-dy_ch/dt``, ``dy/dt = C A x + C E d + C Bp p``),
    its states after the plant's.  ``direct`` [m, nd]: held inputs added to the plant input
    (the SISO input disturbance).  ``x0``: initial plant state; with ``r0`` (initial
    references) the derivative filters start at steady state for the initial q (no derivative
    kick, as :func:`numeric.cips.simulate_two_loop` with ``kick=False``), else at 0."""
    nx, m = Bp.shape
    ny, nd = C.shape[0], E.shape[1]
    M, W = lay.M, lay.W
    G0 = np.zeros((W, W))
    G0[:nx, :nx] = A
    G0[:nx, lay.d:lay.d + nd] = E
    G0[lay.r:lay.r + ny, lay.rd:lay.rd + ny] = np.eye(ny)  # r' = dr/dt (linear over a step)
    G0[lay.v:lay.v + lay.nv, lay.vd:lay.vd + lay.nv] = np.eye(lay.nv)
    cy = np.zeros((ny, W))
    cy[:, :nx] = C
    yd = np.zeros((ny, W))
    yd[:, :nx] = C @ A
    yd[:, lay.d:lay.d + nd] = C @ E
    ydp = C @ Bp
    Ua = np.zeros((len(units), W))
    up = np.zeros((len(units), m))
    srcs = []
    off = nx
    for q, (blk, ch, sg) in enumerate(units):
        nc = blk.Ac.shape[0]
        e = -cy[ch]
        e[lay.r + ch] += 1.0
        src = -cy[ch] if blk.measurement else e
        qd = -yd[ch]
        if not blk.measurement:
            qd[lay.rd + ch] += 1.0
        for j in range(nc):
            G0[off + j] += blk.be[j] * e + blk.bq[j] * src
        G0[off:off + nc, off:off + nc] += blk.Ac
        Ua[q] = sg * (blk.de * e + blk.dq * src + blk.dd * qd)
        Ua[q, off:off + nc] += sg * blk.cc
        up[q] = -sg * blk.dd * ydp[ch]
        srcs.append(src)
        off += nc
    bp = np.zeros((W, m))
    bp[:nx] = Bp
    fd = np.zeros((m, W))
    if direct is not None:
        fd[:, lay.d:lay.d + nd] = direct
    X0 = np.zeros(M)
    if x0 is not None:
        X0[:nx] = x0
    if r0 is not None:
        a0 = np.zeros(W)
        a0[:M] = X0
        a0[lay.r:lay.r + ny] = r0
        off = nx
        for (blk, _ch, _sg), src in zip(units, srcs, strict=True):
            nc = blk.Ac.shape[0]
            for j in np.flatnonzero(blk.bq):  # a PID's filter: w' = q - N w, w(0) = q(0)/N
                X0[off + j] = (src @ a0) / (-blk.Ac[j, j])
            off += nc
    return _Case(G0, bp, cy, Ua, up, fd, X0)


def _solve(L, b):
    """Batched ``L x = b`` (``L`` [B, m, m], ``b`` [B, m, c]); m = 1 is a division; a singular
    ``L`` (a weight vector making the algebraic loop ill-posed) gives non-finite rows."""
    if L.shape[-1] == 1:
        return b / L
    try:
        return np.linalg.solve(L, b)
    except np.linalg.LinAlgError:
        out = np.full(b.shape, np.nan)
        for i in range(L.shape[0]):
            try:
                out[i] = np.linalg.solve(L[i], b[i])
            except np.linalg.LinAlgError:
                pass
        return out


def _per_case(x, B: int, name: str, shape_tail: tuple = ()) -> np.ndarray:
    try:
        a = np.broadcast_to(np.asarray(x, dtype=float), (B,) + shape_tail)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} has shape {np.shape(x)}, expected scalar or "
                         f"{(B,) + shape_tail}") from exc
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite")
    return np.array(a, dtype=float)


def _sig(x, B: int, nt: int, t: np.ndarray, name: str) -> np.ndarray:
    if callable(x):
        x = x(t)
    a = np.asarray(x, dtype=float)
    if a.ndim == 1 and a.size != nt:
        raise InputError(f"{name} has {a.size} samples, the grid has {nt}")
    if a.ndim > 2 or (a.ndim == 2 and a.shape != (B, nt)):
        raise InputError(f"{name} must be scalar, [nt] or [B, nt], got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite")
    return np.array(np.broadcast_to(a, (B, nt)), dtype=float)


def _is_vec(x) -> bool:
    if isinstance(x, (str, bytes, dict, PID)):
        return False
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        return False
    return a.ndim <= 1


def _is_pair(p) -> bool:
    """True for one ``(num, den)`` pair of coefficient lists (not a list of pairs)."""
    return (isinstance(p, (tuple, list)) and len(p) == 2 and _is_vec(p[0]) and _is_vec(p[1])
            and np.ndim(p[1]) == 1)


def _is_ctrl(c) -> bool:
    return isinstance(c, PID) or _is_pair(c)


def _regdiv(x, y, eps):
    """Regularised ratio ``x y / (y^2 + eps^2)`` (= x/y for |y| >> eps, 0 at y = 0)."""
    return x * y / (y * y + eps * eps)


def _noise(noise, t, nt):
    """``noise=dict(power=0.01, sample_time=1e-3, seeds=[...])`` -> ([S, nt] or None, record)."""
    if noise is None:
        return None, None
    if not isinstance(noise, dict) or set(noise) - {"power", "sample_time", "seeds"}:
        raise InputError("noise must be a dict with keys power, sample_time, seeds")
    power = float(noise.get("power", 0.01))
    ts = float(noise.get("sample_time", 1e-3))
    seeds = noise.get("seeds", [23341])
    seeds = [seeds] if np.ndim(seeds) == 0 else list(seeds)
    if not seeds or any(isinstance(s_, bool) or int(s_) != s_ for s_ in seeds):
        raise InputError(f"noise seeds must be integers, got {seeds!r}")
    arr = np.stack([band_limited_white_noise(t, power, ts, int(s_)) for s_ in seeds])
    rec = dict(power=power, sample_time=ts, seeds=[int(s_) for s_ in seeds],
               generator="numpy default_rng(seed).standard_normal * sqrt(power/sample_time), "
                         "held for sample_time")
    return arr, rec


def _add_noise(input_disturbance, arr, t, nt):
    if arr is None:
        return input_disturbance
    base = input_disturbance(t) if callable(input_disturbance) else input_disturbance
    base = np.asarray(base, dtype=float)
    try:
        return np.broadcast_arrays(base, arr)[0] + arr
    except ValueError:
        raise InputError("input_disturbance and noise seeds give different batch sizes") from None


def _check_policy(policy, eps, clip, median_window, flat_eps, damping):
    if policy not in _POLICIES:
        raise InputError(f"policy must be one of {_POLICIES}, got {policy!r}")
    if not (np.isfinite(eps) and eps > 0):
        raise InputError(f"eps must be positive, got {eps!r}")
    if clip is not None:
        try:
            lo, hi = (float(clip[0]), float(clip[1]))
        except (TypeError, ValueError, IndexError):
            raise InputError(f"clip must be None or (w_min, w_max), got {clip!r}") from None
        if not lo < hi:
            raise InputError(f"clip needs w_min < w_max, got {clip!r}")
    if isinstance(median_window, bool) or int(median_window) != median_window \
            or int(median_window) < 1:
        raise InputError(f"median_window must be an integer >= 1, got {median_window!r}")
    if not (np.isfinite(flat_eps) and 0.0 < flat_eps < 1.0):
        raise InputError(f"flat_eps must be in (0, 1), got {flat_eps!r}")
    if not (np.isfinite(damping) and 0.0 <= damping <= 1.0):
        raise InputError(f"damping must be in [0, 1], got {damping!r}")


def _delays(input_delay, B):
    dl = np.asarray(input_delay, dtype=float)
    if not np.all(np.isfinite(dl)) or not np.all(np.equal(np.mod(dl, 1), 0)) or np.any(dl < 0):
        raise InputError("input_delay must be a non-negative whole number of samples")
    try:
        return np.broadcast_to(dl.astype(int), (B,)).copy()
    except ValueError:
        raise InputError(f"input_delay has shape {dl.shape}, expected scalar or ({B},)") from None


def _weight_step(w, d1, d2, grad, n, na, policy, ghist, mw, flat_eps, damping, clip, lo, hi,
                 discarded):
    """One weight update of every case: ``w <- w - alpha g`` (raw; ``na = -alpha[:, None]``) or
    the modified policy (median of the last ``mw`` gradients plus the damped flat-spot
    recursion (4.60)); a non-finite update is discarded (counted in ``discarded``, in place);
    the guard ``clip`` after it.  Returns ``(w, d1, d2)``: the new weights and the last two
    increments actually applied (the raw policy does not use them)."""
    if policy == "modified":
        ghist[:, :, n % mw] = grad
        gf = np.median(ghist[:, :, :min(n + 1, mw)], axis=2)
        dw = na * gf + damping * ((1.0 - flat_eps) * d1 + flat_eps * d2)
    else:
        dw = na * grad
    ok = np.isfinite(dw).all(axis=1)
    if not ok.all():
        discarded += ~ok
        dw = np.where(ok[:, None], dw, 0.0)
    w_new = w + dw
    if clip is not None:
        w_new = np.minimum(np.maximum(w_new, lo), hi)
    if policy == "modified":
        return w_new, w_new - w, d1
    return w_new, d1, d2


def _run(t, dt, cases, lay: _Layout, Sin, wid, k, *, alpha, w0, eps, clip, policy,
         median_window, flat_eps, damping, r, d, g, dl, Cm):
    """Step a batch of B cases (the one stepping code of every entry point).

    ``r`` [B, ny, nt] (linear between samples), ``d`` [B, nd, nt] (held over a sample), ``g``
    [B] input gains, ``dl`` [B] input delays (whole samples), ``Cm`` [m, ny] cost weights;
    ``Sin`` [m, nu] unit -> plant input, ``wid`` [nu] unit -> weight.

    Per sample t_n (weights w_n): the impulses of an ideal derivative (at t[0] a reference
    switched on; with a delay, impulses of i reaching the plant), the right limits of u, i, p,
    y, dy/dt, di/dt, the update, and the exact step to t_{n+1} with w_n held: the closed loop
    ``a' = (G0 + bp P) a`` with the plant-input rows ``P = L^-1 (g S Ua + fd)``, ``L = I - g S
    up`` (S: the weights per input; delayed: ``P = g [v] + fd``), exponentiated by
    :func:`numeric.simulate.expm_taylor` in the coordinates that balance the first step's
    generator, and recomputed when the weights change (only those of the changed cases).

    Cost (issue 15, measured): a sample is ~45 small array operations on the batch plus the
    exponential of the changed cases' [W, W] generators (~12 more, and one product per
    squaring when a diverging law's weights make the generator large): at B = 1-16 the array
    operations dominate (~20x the time of numeric.simulate, whose loop is two array operations
    per sample), at B ~ 75 the matrix products of the exponential."""
    B = len(cases)
    nt = t.size
    M, W, ny, nd, nv = lay.M, lay.W, lay.ny, lay.nd, lay.nv
    m, nu = Sin.shape
    G0 = np.stack([c.G0 for c in cases])
    bp = np.stack([c.bp for c in cases])
    cy = np.stack([c.cy for c in cases])
    Ua = np.stack([c.Ua for c in cases])
    up = np.stack([c.up for c in cases])
    fd = np.stack([c.fd for c in cases])
    # rows over a of y, dy/dt (without p), u (without p), du/dt (without the p and dp/dt
    # terms) and of the held inputs added to p
    R = np.concatenate([cy, cy @ G0, Ua, Ua @ G0, fd], axis=1)
    o1, o2, o3, o4 = ny, 2 * ny, 2 * ny + nu, 2 * ny + 2 * nu
    dyp = cy @ bp  # [B, ny, m]
    uxbp = Ua @ bp  # [B, nu, m]
    Urd = Ua[:, :, lay.rd:lay.rd + ny]  # an ideal derivative on the error: the kick's gain
    has_up = bool(np.any(up != 0.0))
    Sw = np.zeros((k, nu))
    Sw[wid, np.arange(nu)] = 1.0
    inp = np.argmax(Sin, axis=0)
    Skm = (Sw[:, None, :] * Sin[None, :, :]).reshape(k * m, nu).T.copy()
    one_input = m == 1
    plain = one_input and nu == k and bool(np.all(wid == np.arange(k)))  # units = candidates
    w = _per_case(w0, B, "w0", (k,)).copy()
    a = _per_case(alpha, B, "alpha")
    na = -a[:, None]
    lo, hi = (None, None) if clip is None else (float(clip[0]), float(clip[1]))
    mw = int(median_window)
    gc = g[:, None]
    gUa = Ua * g[:, None, None]
    gup = up * g[:, None, None]
    eye = np.eye(m)
    delayed = dl > 0
    anyd, alld = bool(delayed.any()), bool(delayed.all())
    nod = ~delayed
    dcol = delayed[:, None]
    G0dt, bpdt = G0 * dt, bp * dt
    Pdel = fd.copy()  # delayed cases: p = g v + fd a (constant rows)
    if nv:
        Pdel[:, np.arange(m), lay.v + np.arange(m)] += gc

    def mixing(wk):  # [B, m, nu]: the weight of each unit on its plant input
        wq = (wk if plain else wk[:, wid])[:, None, :]
        return wq if one_input else Sin[None] * wq

    def rows_p(S, L, idx=slice(None)):  # [B, m, W]: p = P a, the loop closed (no delay)
        P = S @ gUa[idx] + fd[idx]
        return P if L is None else _solve(L, P)

    S = mixing(w)
    L = eye - S @ gup if has_up else None
    if has_up and np.any(nod & (np.abs(np.linalg.det(L)) < 1e-12)):
        raise InputError("the loop is ill-posed (algebraic loop: det(I - g S C B Kd) = 0)")
    P = np.where(delayed[:, None, None], Pdel, rows_p(S, L)) if anyd else rows_p(S, L)
    # balanced coordinates a = sc a_b, once, from the first step's generator (expm's
    # balancing; any diagonal similarity is exact): every row and column is transformed here
    sc = expm_scaling(G0dt + bpdt @ P)
    col, row = sc[:, None, :], sc[:, :, None]
    G0dt, bpdt, bp = G0dt * col / row, bpdt / row, bp / row
    R, gUa, Ua, fd, Pdel, P = R * col, gUa * col, Ua * col, fd * col, Pdel * col, P * col
    Phi = expm_taylor(G0dt + bpdt @ P)
    PhiX = np.ascontiguousarray(Phi[:, :M])
    wphi = w.copy()
    kphi = np.full(B, -1)  # how expm_taylor treated each case's Phi (expm_taylor_plan)
    subset = bool(np.any(a == 0.0))  # fixed members (else nearly every case changes)
    frozen = bool(np.all(a == 0.0)) or alld  # the step matrix never changes
    # exogenous part of a per sample: [r, d, v, dr/dt, dv/dt] (v filled in the loop)
    ext = np.zeros((nt, B, W - M, 1))
    ext[:, :, :ny, 0] = np.moveaxis(r, 2, 0)
    ext[:, :, ny:ny + nd, 0] = np.moveaxis(d, 2, 0)
    ext[:, :, lay.rd - M:lay.rd - M + ny, 0] = np.moveaxis(signal_slopes(r, dt), 2, 0)
    ext /= sc[None, :, M:, None]
    scv, scvd = sc[:, lay.v:lay.v + nv], sc[:, lay.vd:lay.vd + nv]
    rn = np.ascontiguousarray(np.moveaxis(r, 2, 0))  # [nt, B, ny]
    Y = np.empty((nt, B, ny))
    I_ = np.empty((nt, B, m))
    P_ = np.empty((nt, B, m))
    U = np.empty((nt, B, k * m))
    Wt = np.empty((nt, B, k))
    discarded = np.zeros(B, dtype=int)
    aug = np.empty((B, W, 1))
    aug[:, :M, 0] = np.stack([c.X0 for c in cases]) / sc[:, :M]
    Lb = int(dl.max()) + 1  # circular buffers: slot (n mod Lb) holds sample n
    ip = np.zeros((B, Lb, m))  # i at t_n (right limit)
    im = np.zeros((B, Lb, m))  # i at t_n^- (left limit: the weights of the step before)
    ai = np.zeros((B, Lb, m))  # impulse areas of i at t_n (delayed cases)
    ar = np.arange(B)
    r0 = r[:, :, 0]
    pending = bool(np.any(Urd != 0.0) and np.any(r0 != 0.0))  # the t[0] kick
    ghist = np.zeros((B, k, mw))
    d1 = np.zeros((B, k))  # Δ(t)
    d2 = np.zeros((B, k))  # Δ(t-1)
    v0 = vdot = ok = jj = None
    with np.errstate(all="ignore"):  # a diverging law overflows: reported, not raised
        for n in range(nt):
            aug[:, M:] = ext[n]
            S = mixing(w)
            if has_up:
                L = eye - S @ gup
            if anyd:  # the delay line: i(t - d dt) linear over the step, from the buffers
                jj = n - dl
                ok = (jj >= 0)[:, None] & dcol
                v0 = np.where(ok, ip[ar, jj % Lb], 0.0)
                vdot = (np.where(ok, im[ar, (jj + 1) % Lb], 0.0) - v0) / dt
                aug[:, lay.v:lay.v + m, 0] = v0 / scv
                aug[:, lay.vd:lay.vd + m, 0] = vdot / scvd
            if pending:  # impulses at t_n: the state jump x += B (area of the plant input)
                Au = (Urd @ r0[:, :, None]) if n == 0 else np.zeros((B, nu, 1))
                Ap = np.zeros((B, m, 1))
                if n == 0 and not alld:  # the reference kick, the algebraic loop solved
                    Ak = gc[:, :, None] * (S @ Au)
                    Ap = np.where(nod[:, None, None], Ak if L is None else _solve(L, Ak), 0.0)
                if anyd:
                    Ap = np.where(ok[:, :, None], gc[:, :, None] * ai[ar, jj % Lb][:, :, None],
                                  Ap)
                aug[:, :M] += bp[:, :M] @ Ap
                if anyd:
                    ai[:, n % Lb] = np.where(dcol, (S @ (Au + up @ Ap))[:, :, 0], 0.0)
                    pending = bool(np.any(ai != 0.0))
                else:
                    pending = False
            O = R @ aug
            U0 = O[:, o2:o3]
            p = gc * (S @ U0)[:, :, 0] + O[:, o4:, 0]
            if L is not None and not alld:
                p = _solve(L, p[:, :, None])[:, :, 0]
            if anyd:
                p = np.where(dcol, gc * v0 + O[:, o4:, 0], p)
            pc = p[:, :, None]
            u = (U0 + up @ pc)[:, :, 0] if has_up else U0[:, :, 0]
            yd = O[:, o1:o2, 0] + (dyp @ pc)[:, :, 0]
            # law: d e_inst/dt and di/dt (weights frozen over the sample)
            du = O[:, o3:o4] + uxbp @ pc
            didt = (S @ du)[:, :, 0]
            if L is not None:
                if anyd:  # delayed: dp/dt = g dv/dt
                    dl_ = (S @ (du + up @ (gc * vdot)[:, :, None]))[:, :, 0]
                if not alld:  # no delay: dp/dt = g di/dt, algebraic
                    didt = _solve(L, didt[:, :, None])[:, :, 0]
                if anyd:
                    didt = np.where(dcol, dl_, didt)
            y = O[:, :o1, 0]
            ye = (y - rn[n]) * yd
            dedt = ye if ny == 1 and one_input else ye @ Cm.T  # [B, m]
            if ny == 1 and one_input and Cm[0, 0] != 1.0:
                dedt = dedt * Cm[0, 0]
            ratio = _regdiv(dedt, didt, eps)
            grad = u * ratio if plain else (u * ratio[:, inp]) @ Sw.T  # [B, k]
            i_n = (S @ u[:, :, None])[:, :, 0]
            Y[n] = y
            I_[n] = i_n
            P_[n] = p
            U[n] = u if plain else u @ Skm
            Wt[n] = w
            if not frozen and (w != wphi).any():  # the step matrix of w_n
                chg = nod & (w != wphi).any(axis=1) if anyd else None
                if chg is None and subset:  # only where w or expm_taylor's treatment changed
                    Gn = G0dt + bpdt @ rows_p(S, L)
                    deg, pw = expm_taylor_plan(Gn)
                    key = np.full(B, deg) if pw is None else 1000 + pw
                    need = (w != wphi).any(axis=1) | (key != kphi)
                    if need.sum() > 0.75 * B:
                        Phi = expm_taylor(Gn, (deg, pw))
                    else:
                        ix = np.flatnonzero(need)
                        Phi[ix] = expm_taylor(Gn[ix], (deg, None if pw is None else pw[ix]))
                    kphi = key
                elif chg is None or chg.all():
                    Phi = expm_taylor(G0dt + bpdt @ rows_p(S, L))
                else:
                    Phi[chg] = expm_taylor(G0dt[chg] + bpdt[chg] @ rows_p(
                        S[chg], None if L is None else L[chg], chg))
                PhiX = np.ascontiguousarray(Phi[:, :M])
                wphi = w
            if anyd:  # i at t_{n+1}^- (the end of this step, weights w_n) for the delay line
                am = Phi @ aug
                um = Ua @ am + up @ (Pdel @ am)
                im[:, (n + 1) % Lb] = (S @ um)[:, :, 0]
                ip[:, n % Lb] = i_n
                aug[:, :M] = am[:, :M]
            else:
                np.matmul(PhiX, aug, out=aug[:, :M])
            w, d1, d2 = _weight_step(w, d1, d2, grad, n, na, policy, ghist, mw, flat_eps,
                                     damping, clip, lo, hi, discarded)
    Y = np.moveaxis(Y, 0, 2)
    bad = ~np.all(np.isfinite(Y), axis=1)
    diverged_at = np.where(bad.any(axis=1), bad.argmax(axis=1), -1)
    settings = dict(alpha=a.tolist(), w0=Wt[0].tolist(), eps=eps, clip=clip,
                    policy=policy, median_window=mw, flat_eps=flat_eps, damping=damping,
                    dt=dt, regularisation="x*y/(y^2+eps^2)", model=_MODEL)
    return dict(t=t, y=Y, i=np.moveaxis(I_, 0, 2), p=np.moveaxis(P_, 0, 2), e=r - Y,
                u=np.moveaxis(U.reshape(nt, B, k, m), 0, 3), w=np.moveaxis(Wt, 0, 2),
                discarded=discarded, diverged_at=diverged_at, settings=settings)


def simulate_adaptive(plants, candidates, t, *, alpha=1.0, w0=1.0, eps: float = 1e-6,
                      clip=None, policy: str = "raw", median_window: int = 5,
                      flat_eps: float = 0.5, damping: float = 0.9,
                      reference=1.0, input_disturbance=0.0, input_gain=1.0,
                      input_delay=0, noise=None) -> AdaptiveResult:
    """Simulate the adaptive mixing ``i = sum_n w_n u_n`` (4.1) with the update (4.8)/(4.13)
    (``policy="raw"``) or the modified policy of Section 4.4 (``policy="modified"``), batched
    over B cases.  See the module docstring for arguments and the model.

    Parameters
    ----------
    plants : tuple or list of tuple
        One strictly proper ``(num, den)``, or a list of B of them.
    candidates : list
        k controllers (:class:`numeric.simulate.PID` or proper ``(num, den)`` on e), shared
        by every case, or a list of B such lists.
    t : array_like
        The uniform grid; its step is the weights' sample time.
    alpha : float or array_like, optional
        The learning rate (0: the fixed-sum loop); scalar or ``[B]``.
    w0 : float or array_like, optional
        The initial weights: scalar, ``[k]`` or ``[B, k]``.
    eps : float, optional
        Regularisation of the rate ratio, ``x y / (y^2 + eps^2)``.
    clip : tuple of float, optional
        The weight guard ``(w_min, w_max)``, applied after each update.
    policy : {"raw", "modified"}, optional
        The update (4.8)/(4.13), or the modified policy of Section 4.4 (module docstring).
    median_window : int, optional
        Samples of the gradient's median filter (modified policy).
    flat_eps : float, optional
        The ε of (4.60), in (0, 1) (modified policy).
    damping : float, optional
        ρ in [0, 1] of the flat-spot recursion (modified policy).
    reference : float, array_like or callable, optional
        Scalar, ``[nt]``, ``[B, nt]`` or a callable of t; linear between samples.
    input_disturbance : float or array_like, optional
        Added to the plant input, held over each sample: scalar, ``[nt]`` or ``[B, nt]``.
    input_gain : float or array_like, optional
        The plant input gain, scalar or ``[B]``.
    input_delay : int or array_like, optional
        The input delay in whole samples, int or ``[B]``.
    noise : dict, optional
        ``dict(power=..., sample_time=..., seeds=[...])``: one case per seed of
        :func:`band_limited_white_noise` added to ``input_disturbance``.

    Returns
    -------
    AdaptiveResult

    Examples
    --------
    With ``alpha = 0`` two candidates are the loop of their sum (here a PID):

    >>> from numeric.simulate import PID, simulate
    >>> plant, t = ([1.0], [1.0, 1.0, 0.0]), np.linspace(0.0, 5.0, 501)
    >>> r = simulate_adaptive(plant, [PID(2.0, 0.5, 0.0), PID(1.0, 0.0, 0.5)], t, alpha=0.0)
    >>> fixed = simulate(plant, PID(3.0, 0.5, 0.5), t)
    >>> r.y.shape, bool(np.allclose(r.y, fixed.y, atol=1e-12)), r.w[0, :, -1].tolist()
    ((1, 501), True, [1.0, 1.0])
    """
    t, dt = uniform_grid(t)
    nt = t.size
    dt = float(dt)
    _check_policy(policy, eps, clip, median_window, flat_eps, damping)
    narr, nrec = _noise(noise, t, nt)
    input_disturbance = _add_noise(input_disturbance, narr, t, nt)
    if _is_pair(plants) or is_plant(plants):
        plants = [plants]
    plants = list(plants)
    if candidates and _is_ctrl(candidates[0]):
        cand_lists = [list(candidates)]
    else:
        cand_lists = [list(c) for c in candidates]
    if not cand_lists or not cand_lists[0]:
        raise InputError("give at least one candidate controller")
    k = len(cand_lists[0])
    if any(len(c) != k for c in cand_lists):
        raise InputError("every case needs the same number k of candidate controllers")
    ex = [len(plants), len(cand_lists), np.size(input_gain), np.size(input_delay),
          np.shape(w0)[0] if np.ndim(w0) == 2 else 1,
          np.shape(alpha)[0] if np.ndim(alpha) == 1 else 1,
          np.shape(reference)[0] if np.ndim(reference) == 2 else 1,
          np.shape(input_disturbance)[0] if np.ndim(input_disturbance) == 2 else 1]
    B = max(ex)
    for name, lst in (("plants", plants), ("candidates", cand_lists)):
        if len(lst) not in (1, B):
            raise InputError(f"{name}: got {len(lst)} cases, expected 1 or {B}")
    ctrls = [[_ctrl(c) for c in cl] for cl in cand_lists]
    ss = []
    for p in plants:
        if not (_is_pair(p) or is_plant(p)):
            raise InputError("a plant must be a (num, den) pair of coefficient lists, a SISO "
                             "python-control system or a plant file object")
        ss.append(_plant_ss(p))
    g = _per_case(input_gain, B, "input_gain")
    dl = _delays(input_delay, B)
    r = _sig(reference, B, nt, t, "reference")[:, None, :]
    di = _sig(input_disturbance, B, nt, t, "input_disturbance")[:, None, :]
    M = max(ss[b % len(ss)][0].shape[0] + sum(c.Ac.shape[0] for c in ctrls[b % len(ctrls)])
            for b in range(B))
    lay = _Layout(M, 1, 1, 1 if np.any(dl) else 0)
    built = {}
    cases = []
    for b in range(B):
        key = (b % len(ss), b % len(ctrls))
        if key not in built:
            A, Bm, C = ss[key[0]]
            built[key] = _assemble(A, Bm, C, np.zeros((A.shape[0], 1)),
                                   [(c, 0, 1.0) for c in ctrls[key[1]]], lay,
                                   direct=np.ones((1, 1)))
        cases.append(built[key])
    out = _run(t, dt, cases, lay, np.ones((1, k)), np.arange(k), k, alpha=alpha, w0=w0,
               eps=eps, clip=clip, policy=policy, median_window=median_window,
               flat_eps=flat_eps, damping=damping, r=r, d=di, g=g, dl=dl, Cm=np.ones((1, 1)))
    for name in ("y", "e", "i", "p"):
        out[name] = out[name][:, 0]
    out["u"] = out["u"][:, :, 0]
    out["settings"].update(input_gain=g.tolist(), input_delay=dl.tolist(), cost=[1.0],
                           noise=nrec)
    return AdaptiveResult(**out)


def simulate_adaptive_cips(C1, C2, t, *, params=None, set: str = "exact", theta0: float = 0.1,
                           x0: float = 0.0, cost=(2.0, 2.0), alpha=1.0, w0=1.0,
                           eps: float = 1e-6, clip=None, policy: str = "raw",
                           median_window: int = 5, flat_eps: float = 0.5, damping: float = 0.9,
                           input_disturbance=0.0, input_gain=1.0,
                           input_delay=0, kick: bool = False, noise=None) -> AdaptiveResult:
    """The two-loop CIPS with the two *loops* as the candidates (one reading of Section
    5.5.2.3, Fig. 5.23, (5.151)-(5.161)): ``u_1 = -C1[e_x]`` and ``u_2 = C2[e_θ]`` (so that
    w = (1, 1) is the two-loop PID ``u = C2[e_θ] - C1[e_x]`` of ``numeric.cips``), mixed as
    ``i = w_1 u_1 + w_2 u_2`` (5.151), on the thesis's reduced linear plant
    (``numeric.cips.linear_model(params, set, model="thesis")``, b = d = 0).  The update is the
    ratio-of-rates rule with ``e_inst = θ^2 + x^2`` (5.152), i.e. ``cost = (2, 2)`` on
    ``(y_j - r_j) dy_j/dt`` ((5.160)-(5.161) carry the factor 2).  References are 0.
    ``kick=False`` starts derivative filters at steady state for the initial measurement (as
    :func:`numeric.cips.simulate_two_loop`); ``kick=True`` starts them at 0.
    The thesis's Sections 5.5.2.4 and 5.5.3.1 weight whole designs instead (w1 the LQR-PID,
    w2 the SBL-PID, (5.163)): :func:`simulate_adaptive_cips_designs`.

    Result: ``y``, ``e`` are ``[B, 2, nt]`` (x, θ); the rest as :func:`simulate_adaptive`.

    Parameters
    ----------
    C1, C2 : numeric.simulate.PID
        The cart-position loop and the angle loop (the two candidates).
    t : array_like
        The uniform grid.
    params : Params, dict or None, optional
        The CIPS parameters (default Table 5.1, :func:`numeric.cips.linear_model`).
    set : {"exact", "approximated"}, optional
        The coefficient set of :func:`numeric.cips.linear_model`.
    theta0 : float or array_like, optional
        The initial angle (rad).
    x0 : float, optional
        The initial cart position.
    cost : tuple of float, optional
        The weights of ``(x, θ)`` in the instantaneous cost (``(2, 2)``: ``θ^2 + x^2``).
    kick : bool, optional
        Start the derivative filters at 0 (else at steady state for the initial measurement).
    alpha, w0, eps, clip, policy, median_window, flat_eps, damping : optional
        The law and the policy, as :func:`simulate_adaptive`.
    input_disturbance, input_gain, input_delay, noise : optional
        The case inputs, as :func:`simulate_adaptive` (``input_delay`` in whole samples).
    """
    for c in (C1, C2):
        if not isinstance(c, PID):
            raise InputError("C1 and C2 must be numeric.simulate.PID controllers")
    return _cips([[(C1, 0)], [(C2, 1)]], t, "u1 = -C1[e_x], u2 = C2[e_theta]", params=params,
                 set=set, model="thesis", theta0=theta0, x0=x0, cost=cost, alpha=alpha, w0=w0,
                 eps=eps, clip=clip, policy=policy, median_window=median_window,
                 flat_eps=flat_eps, damping=damping, input_disturbance=input_disturbance,
                 input_gain=input_gain, input_delay=input_delay, kick=kick, noise=noise)


def simulate_adaptive_cips_designs(designs, t, *, params=None, set: str = "exact",
                                   model: str = "thesis", theta0=0.1, x0: float = 0.0,
                                   cost=(2.0, 2.0), alpha=1.0, w0=1.0, eps: float = 1e-6,
                                   clip=None, policy: str = "raw", median_window: int = 5,
                                   flat_eps: float = 0.5, damping: float = 0.9,
                                   input_disturbance=0.0, input_gain=1.0, input_delay=0,
                                   kick: bool = False, noise=None) -> AdaptiveResult:
    """The CIPS with **whole two-loop designs** as the candidates (Sections 5.5.2.4, 5.5.3:
    w1 weights the LQR-PID [1], w2 the SBL-PID [2]; the characteristic equation (5.163) scales
    every gain of design n by w_n).

    ``designs = [(C_x^1, C_θ^1), (C_x^2, C_θ^2), ...]``: k pairs of
    :class:`numeric.simulate.PID` (cart loop, angle loop; ``None`` for an absent loop);
    candidate n's output is ``u_n = C_θ^n[e_θ] - C_x^n[e_x]`` and ``i = sum_n w_n u_n``.
    ``model``: ``"thesis"`` (the reduced plants P1 = b1/s^2, P2 = b2/(s^2 - a2) of (5.149)-
    (5.150), as (5.163)) or ``"linearised"`` (the exact linearisation without friction, with the
    θ -> x'' coupling: the plant Tables 5.7-5.8 regenerate with).  ``theta0`` scalar or [B]; the
    other keywords and the result as :func:`simulate_adaptive_cips`.  With ``alpha = 0`` and
    weights w this is the two-loop PID with the weighted summed gains (equal to
    :func:`numeric.cips.simulate_two_loop` to rounding; tested).

    Parameters
    ----------
    designs : list of tuple
        k pairs ``(C_x, C_θ)`` of :class:`numeric.simulate.PID` (``None``: an absent loop).
    t : array_like
        The uniform grid.
    params, set : optional
        The CIPS parameters and coefficient set, as :func:`simulate_adaptive_cips`.
    model : {"thesis", "linearised"}, optional
        The reduced plants of (5.149)-(5.150), or the exact linearisation without friction.
    theta0 : float or array_like, optional
        The initial angle (rad), scalar or ``[B]``.
    x0, cost, kick : optional
        As :func:`simulate_adaptive_cips`.
    alpha, w0, eps, clip, policy, median_window, flat_eps, damping : optional
        The law and the policy, as :func:`simulate_adaptive`.
    input_disturbance, input_gain, input_delay, noise : optional
        The case inputs, as :func:`simulate_adaptive` (``input_delay`` in whole samples).
    """
    designs = list(designs)
    if not designs:
        raise InputError("give at least one design (a pair of PIDs)")
    groups = []
    for n, d in enumerate(designs):
        if not (isinstance(d, (tuple, list)) and len(d) == 2):
            raise InputError(f"design {n + 1}: expected a pair (cart PID, angle PID)")
        if all(c is None for c in d):
            raise InputError(f"design {n + 1}: both loops are empty")
        for c in d:
            if c is not None and not isinstance(c, PID):
                raise InputError(f"design {n + 1}: loops must be numeric.simulate.PID or None")
        groups.append([(c, ch) for ch, c in enumerate(d) if c is not None])
    return _cips(groups, t, "u_n = C_theta^n[e_theta] - C_x^n[e_x] (whole designs)",
                 params=params, set=set, model=model, theta0=theta0, x0=x0, cost=cost,
                 alpha=alpha, w0=w0, eps=eps, clip=clip, policy=policy,
                 median_window=median_window, flat_eps=flat_eps, damping=damping,
                 input_disturbance=input_disturbance, input_gain=input_gain,
                 input_delay=input_delay, kick=kick, noise=noise)


def _cips(groups, t, label, *, params, set, model, theta0, x0, cost, alpha, w0, eps, clip,
          policy, median_window, flat_eps, damping, input_disturbance, input_gain,
          input_delay, kick, noise) -> AdaptiveResult:
    """Shared core of the two CIPS entry points: candidate n is the sum of the single-loop
    controllers ``groups[n] = [(PID, channel), ...]`` (channel 0 = x with sign -1, 1 = θ with
    sign +1): units of one weight, summed by the mixing."""
    from numeric.cips import linear_model  # local: cips is heavy (sympy lambdify at import)

    t, dt = uniform_grid(t)
    nt = t.size
    dt = float(dt)
    _check_policy(policy, eps, clip, median_window, flat_eps, damping)
    if model not in ("thesis", "linearised"):
        raise InputError(f"model must be 'thesis' or 'linearised', got {model!r}")
    narr, nrec = _noise(noise, t, nt)
    input_disturbance = _add_noise(input_disturbance, narr, t, nt)
    if model == "thesis":
        A, Bm, C = linear_model(params, set=set, model="thesis")
    else:
        A, Bm, C = linear_model(params, set=set, model="linearised", damping=False)
    cost = np.asarray(cost, dtype=float)
    if cost.shape != (2,) or not np.all(np.isfinite(cost)) or np.any(cost < 0):
        raise InputError(f"cost must be two non-negative numbers, got {cost!r}")
    B = max(np.size(input_gain), np.size(input_delay), np.size(theta0),
            np.shape(w0)[0] if np.ndim(w0) == 2 else 1,
            np.shape(alpha)[0] if np.ndim(alpha) == 1 else 1,
            np.shape(input_disturbance)[0] if np.ndim(input_disturbance) == 2 else 1)
    th0 = _per_case(theta0, B, "theta0")
    if not (np.all(np.isfinite(th0)) and np.isfinite(float(x0))):
        raise InputError("theta0 and x0 must be finite")
    flat = [(c, ch) for grp in groups for c, ch in grp]
    units = [(_ctrl(c), ch, -1.0 if ch == 0 else 1.0) for c, ch in flat]
    owner = np.repeat(np.arange(len(groups)), [len(g_) for g_ in groups])
    k = len(groups)
    g = _per_case(input_gain, B, "input_gain")
    dl = _delays(input_delay, B)
    di = _sig(input_disturbance, B, nt, t, "input_disturbance")[:, None, :]
    lay = _Layout(A.shape[0] + sum(u[0].Ac.shape[0] for u in units), 2, 1,
                  1 if np.any(dl) else 0)
    cases, built = [], {}
    for b in range(B):
        key = float(th0[b])
        if key not in built:
            X0 = np.zeros(A.shape[0])
            X0[0], X0[2] = float(x0), key  # state (x, xd, theta, thetad)
            built[key] = _assemble(A, Bm, C, np.zeros((A.shape[0], 1)), units, lay,
                                   direct=np.ones((1, 1)), x0=X0,
                                   r0=None if kick else np.zeros(2))
        cases.append(built[key])
    r = np.zeros((B, 2, nt))
    out = _run(t, dt, cases, lay, np.ones((1, len(units))), owner, k, alpha=alpha, w0=w0,
               eps=eps, clip=clip, policy=policy, median_window=median_window,
               flat_eps=flat_eps, damping=damping, r=r, d=di, g=g, dl=dl, Cm=cost[None, :])
    out["i"] = out["i"][:, 0]
    out["p"] = out["p"][:, 0]
    out["u"] = out["u"][:, :, 0]
    out["settings"].update(input_gain=g.tolist(), input_delay=dl.tolist(),
                           cost=list(map(float, cost)),
                           plant=f"numeric.cips.linear_model(model={model!r})", set=set,
                           theta0=float(th0[0]) if np.all(th0 == th0[0]) else th0.tolist(),
                           x0=float(x0), kick=bool(kick), noise=nrec, candidates=label)
    return AdaptiveResult(**out)


# ------------------------------------------------------------------- several plant inputs
def _matrix(x, name: str, shape: tuple) -> np.ndarray:
    """A finite float matrix of the given shape (None in ``shape`` = any size)."""
    try:
        a = np.array(x, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a numeric matrix") from None
    if a.ndim == 1 and len(shape) == 2 and shape[1] == 1:
        a = a[:, None]
    if a.ndim != len(shape) or any(s is not None and s != d for s, d in zip(shape, a.shape,
                                                                            strict=True)):
        want = "x".join("n" if s is None else str(s) for s in shape)
        raise InputError(f"{name} has shape {a.shape}, expected {want}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite")
    return a


def _sig3(x, B: int, rows: int, nt: int, t, name: str) -> np.ndarray:
    """Signal of ``rows`` channels: scalar, [nt], [rows, nt] or [B, rows, nt] (or a callable of
    t returning one of these) -> [B, rows, nt]."""
    if callable(x):
        x = x(t)
    a = np.asarray(x, dtype=float)
    if a.ndim == 1:
        if a.size != nt:
            raise InputError(f"{name} has {a.size} samples, the grid has {nt}")
        a = a[None, None, :]
    elif a.ndim == 2:
        if a.shape != (rows, nt):
            raise InputError(f"{name} must be scalar, [nt], [{rows}, nt] or [B, {rows}, nt], "
                             f"got shape {a.shape}")
        a = a[None]
    elif a.ndim == 3:
        if a.shape[1:] != (rows, nt) or a.shape[0] not in (1, B):
            raise InputError(f"{name} must be scalar, [nt], [{rows}, nt] or [B, {rows}, nt], "
                             f"got shape {a.shape}")
    elif a.ndim > 3:
        raise InputError(f"{name} has too many dimensions ({a.ndim})")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite")
    return np.array(np.broadcast_to(a, (B, rows, nt)), dtype=float)


def _mimo_candidates(candidates, m: int) -> list[list]:
    """k controllers shared by every area, or m lists of k (area j's own candidates)."""
    if not isinstance(candidates, (list, tuple)) or not candidates:
        raise InputError("give at least one candidate controller")
    if _is_ctrl(candidates[0]):
        per = [list(candidates)] * m
    else:
        per = [list(c) if isinstance(c, (list, tuple)) else [c] for c in candidates]
        if len(per) != m:
            raise InputError(f"candidates: got {len(per)} per-area lists, the plant has "
                             f"{m} inputs")
    k = len(per[0])
    if k == 0 or any(len(c) != k for c in per):
        raise InputError("every area needs the same number k >= 1 of candidate controllers")
    for c in per:
        for x in c:
            if not _is_ctrl(x):
                raise InputError("a candidate controller must be a numeric.simulate.PID or "
                                 "(num, den)")
    return per


def _indices_of(x, m: int, ny: int, name: str) -> list[int]:
    if np.ndim(x) != 1 or len(x) != m:
        raise InputError(f"{name} needs one output index per plant input ({m})")
    out = []
    for v in x:
        if isinstance(v, bool) or not float(v).is_integer() or not 0 <= int(v) < ny:
            raise InputError(f"{name}: {v!r} is not an output index in [0, {ny})")
        out.append(int(v))
    return out


def simulate_adaptive_mimo(A, B, C, candidates, t, *, measure, cost=None, E=None,
                           disturbance=0.0, reference=0.0, x0=None, alpha=1.0, w0=1.0,
                           eps: float = 1e-6, clip=None, policy: str = "raw",
                           median_window: int = 5, flat_eps: float = 0.5,
                           damping: float = 0.9) -> AdaptiveResult:
    """Adaptive mixing on a plant with **several inputs** (one per area; the two-area LFC of
    Section 6.4.2 Case 3): candidate n in area j acts on plant input j.

    Plant ``x' = A x + B p + E d``, ``y = C x`` (strictly proper: no feedthrough), ``B``
    [nx, m], ``C`` [ny, nx], ``E`` [nx, nd] (default: no exogenous input).  Area j's candidates
    ``C_n`` act on ``e_j = r_j - y_{measure[j]}`` and its input is (6.34) per area,
    ``p_j = U_j = sum_n w_n u_{n,j}``, ``u_{n,j} = C_n[e_j]``, with **global** weights
    ``w_1..w_k`` shared by the areas.

    * ``candidates``: k controllers used in every area, or m lists of k (area j's own);
      a controller is a :class:`numeric.simulate.PID` or a proper ``(num, den)`` on e;
    * ``measure``: m output indices (the controllers' measured output per area);
    * ``cost``: the instantaneous cost ``e_inst = sum_j e_inst,j``; ``None`` = ``sum_j
      (r - y_{measure[j]})^2/2``; m output indices (e.g. each area's Δf while the controllers
      see its ACE); or an [m, ny] matrix ``Cm`` of non-negative weights, ``e_inst,j = sum_c
      Cm[j, c] (r_c - y_c)^2/2``;
    * ``disturbance``: d, scalar, [nt], [nd, nt] or [B, nd, nt], held over each sample (a step
      on a grid point is therefore exact); ``reference``: scalar, [nt], [ny, nt] or [B, ny, nt],
      linear between samples (an ideal derivative on the error sees its slope and the kick of
      a nonzero ``r[0]``);
    * ``x0``: initial plant state (controller states start at 0); the other keywords as
      :func:`simulate_adaptive` (no input gain or delay here).  B runs of the *same* plant
      (batch from ``alpha`` [B], ``w0`` [B, k], ``disturbance`` / ``reference`` [B, ...]).

    Update (our reading of (6.37)-(6.39) for several areas: the chain rule of each area through
    its own control, the thesis's "B_i G_i" per area, summed over the areas)::

        g_n = sum_j u_{n,j} (d e_inst,j/dt) / (dU_j/dt),   w_n <- w_n - alpha g_n,

    ``d e_inst,j/dt = sum_c Cm[j, c] (y_c - r_c) dy_c/dt`` with ``dy/dt = C A x + C B p + C E d``
    from the model, ``dU_j/dt`` from the controllers' models (weights frozen over a sample),
    the same regularised division.  With one input this is :func:`simulate_adaptive`'s law
    (tested equal to rounding).  With ``alpha = 0`` it is the fixed-sum MIMO loop (the
    continuous loop; the two-area LFC equals :func:`numeric.lfc.simulate_lfc` to rounding).

    Result (:class:`AdaptiveResult`): ``y``, ``e`` [B, ny, nt]; ``i``, ``p`` [B, m, nt] (no
    gain or delay: p = i); ``u`` [B, k, m, nt]; ``w`` [B, k, nt]; ``discarded``, ``diverged_at``
    [B]; ``settings`` (also ``measure`` and the cost matrix ``cost``).

    Parameters
    ----------
    A, B, C : array_like
        The plant ``x' = A x + B p``, ``y = C x``: ``[nx, nx]``, ``[nx, m]``, ``[ny, nx]``.
    candidates : list
        k controllers used in every area, or m lists of k.
    t : array_like
        The uniform grid.
    measure : sequence of int
        Per area, the output its controllers measure (keyword only, as all below).
    cost : sequence of int or array_like, optional
        The instantaneous cost: ``None``, m output indices or an ``[m, ny]`` weight matrix.
    E : array_like, optional
        ``[nx, nd]``: the exogenous inputs' matrix.
    disturbance : float or array_like, optional
        d: scalar, ``[nt]``, ``[nd, nt]`` or ``[B, nd, nt]``, held over each sample.
    reference : float or array_like, optional
        Scalar, ``[nt]``, ``[ny, nt]`` or ``[B, ny, nt]``, linear between samples.
    x0 : array_like, optional
        The initial plant state (default 0).
    alpha, w0, eps, clip, policy, median_window, flat_eps, damping : optional
        The law and the policy, as :func:`simulate_adaptive`.

    Examples
    --------
    One input: the law and the loop of :func:`simulate_adaptive` (``alpha = 0``: the loop of
    the candidates' sum).

    >>> from numeric.simulate import PID
    >>> A, B, C = [[0.0, 1.0], [0.0, -1.0]], [[0.0], [1.0]], [[1.0, 0.0]]   # 1/(s^2 + s)
    >>> t, pids = np.linspace(0.0, 5.0, 501), [PID(2.0, 0.5, 0.0), PID(1.0, 0.0, 0.5)]
    >>> mimo = simulate_adaptive_mimo(A, B, C, pids, t, measure=[0], reference=1.0, alpha=0.0)
    >>> siso = simulate_adaptive(([1.0], [1.0, 1.0, 0.0]), pids, t, alpha=0.0)
    >>> mimo.y.shape, bool(np.allclose(mimo.y[:, 0], siso.y, atol=1e-10))
    ((1, 1, 501), True)
    """
    t, dt = uniform_grid(t)
    nt = t.size
    dt = float(dt)
    _check_policy(policy, eps, clip, median_window, flat_eps, damping)
    A = _matrix(A, "A", (None, None))
    nx = A.shape[0]
    if nx == 0 or A.shape[1] != nx:
        raise InputError(f"A must be square and non-empty, got shape {A.shape}")
    Bu = _matrix(B, "B", (nx, None))
    m = Bu.shape[1]
    if m == 0:
        raise InputError("the plant needs at least one input")
    Cy = _matrix(C, "C", (None, nx))
    ny = Cy.shape[0]
    Em = np.zeros((nx, 1)) if E is None else _matrix(E, "E", (nx, None))
    nd = Em.shape[1]
    meas = _indices_of(measure, m, ny, "measure")
    if cost is None:
        Cm = np.zeros((m, ny))
        Cm[np.arange(m), meas] = 1.0
    elif np.ndim(cost) == 1:
        Cm = np.zeros((m, ny))
        Cm[np.arange(m), _indices_of(cost, m, ny, "cost")] = 1.0
    else:
        Cm = _matrix(cost, "cost", (m, ny))
        if np.any(Cm < 0):
            raise InputError("cost weights must be non-negative")
    per = _mimo_candidates(candidates, m)
    k = len(per[0])
    if x0 is not None:
        x0 = _matrix(x0, "x0", (nx,))
    units = [(_ctrl(per[j][n]), meas[j], 1.0) for j in range(m) for n in range(k)]
    Sin = np.zeros((m, m * k))
    Sin[np.repeat(np.arange(m), k), np.arange(m * k)] = 1.0
    wid = np.tile(np.arange(k), m)
    Bn = max(np.shape(w0)[0] if np.ndim(w0) == 2 else 1,
             np.shape(alpha)[0] if np.ndim(alpha) == 1 else 1,
             np.shape(disturbance)[0] if np.ndim(disturbance) == 3 else 1,
             np.shape(reference)[0] if np.ndim(reference) == 3 else 1)
    r = _sig3(reference, Bn, ny, nt, t, "reference")
    d = _sig3(disturbance, Bn, nd, nt, t, "disturbance")
    lay = _Layout(nx + sum(u[0].Ac.shape[0] for u in units), ny, nd, 0)
    case = _assemble(A, Bu, Cy, Em, units, lay, x0=x0)
    out = _run(t, dt, [case] * Bn, lay, Sin, wid, k, alpha=alpha, w0=w0, eps=eps, clip=clip,
               policy=policy, median_window=median_window, flat_eps=flat_eps, damping=damping,
               r=r, d=d, g=np.ones(Bn), dl=np.zeros(Bn, dtype=int), Cm=Cm)
    out["settings"].update(measure=meas, cost=Cm.tolist(), inputs=m,
                           law="g_n = sum_j u_nj (d e_inst,j/dt)/(dU_j/dt)")
    return AdaptiveResult(**out)


# ------------------------------------------------------------------------- the LFC plant
def lfc_state_space(params) -> dict:
    """The linear LFC plant of :mod:`numeric.lfc` with the control inputs open: for a
    :class:`numeric.lfc.MultiArea` (or one :class:`numeric.lfc.AreaParams`) per area i

    ``Δf_i' = (K_P,i (ΔP_G,i - ΔP_d,i - ΔP_tie,i) - Δf_i)/T_P,i``, turbine ``x_T' = (X_G -
    x_T)/T_T`` (reheat: ``x_R' = (x_T - x_R)/T_R``, ``ΔP_G = c x_T + (1 - c) x_R``), governor
    ``X_G' = (U_i - Δf_i/R_i - X_G)/T_G``, tie line ``ΔP_tie,i' = 2 pi sum_j T_ij (Δf_i -
    Δf_j)`` (6.6) -- the equations :func:`numeric.lfc.simulate_lfc` uses (tested equal), both
    generated from the block equations of :func:`derive.models.lfc.plant_state_space`
    (:mod:`numeric.models.lfc`).

    Returns ``dict(A, B, E, C, outputs, states)``: ``B`` [nx, m] the control inputs U_i
    (added to the governor input), ``E`` [nx, m] the loads ΔP_d,i (at the power-system
    input), ``C`` rows ``ACE_1..ACE_m, Δf_1..Δf_m, ΔP_tie,1..ΔP_tie,m`` with ``ACE_i = B_i
    Δf_i + ΔP_tie,i`` (6.5) (one area: ACE = Δf, ΔP_tie = 0).

    Parameters
    ----------
    params : MultiArea or AreaParams
        The areas (:mod:`numeric.lfc`).

    Examples
    --------
    >>> from numeric.lfc import nominal
    >>> ss = lfc_state_space(nominal("two_area"))
    >>> ss["A"].shape, ss["B"].shape, ss["outputs"][:3]
    ((8, 8), (8, 2), ['ACE1', 'ACE2', 'df1'])
    """
    from numeric import lfc  # local: numeric.lfc is not needed by the other entry points
    from numeric.models import lfc as mlfc

    if isinstance(params, lfc.MultiArea):
        areas, Tm = list(params.areas), params.tie_matrix()
    elif isinstance(params, lfc.AreaParams):
        areas, Tm = [params], np.zeros((1, 1))
    else:
        raise InputError("params must be numeric.lfc.MultiArea or AreaParams")
    M, names, outputs = mlfc.plant_matrices(tuple(a.reheat for a in areas),
                                            mlfc.plant_values(areas, Tm))
    A, Bu, E, C = (np.array(M[k], dtype=float) for k in ("A", "B", "E", "C"))
    return dict(A=A, B=Bu, E=E, C=C, outputs=list(outputs), states=list(names))


def _loads(load, t_load, m: int, t: np.ndarray, dt: float) -> np.ndarray:
    amp = np.zeros(m)
    lv = np.atleast_1d(np.asarray(load, dtype=float))
    if lv.size == 1 and np.ndim(load) == 0:
        amp[0] = lv[0]
    elif lv.size == m:
        amp[:] = lv
    else:
        raise InputError(f"load must be a scalar (area 1) or one amplitude per area ({m})")
    tl = np.broadcast_to(np.atleast_1d(np.asarray(t_load, dtype=float)), (m,)) \
        if np.size(t_load) in (1, m) else None
    if tl is None:
        raise InputError(f"t_load must be a scalar or one time per area ({m})")
    if not (np.all(np.isfinite(amp)) and np.all(np.isfinite(tl))):
        raise InputError("load and t_load must be finite")
    return (t[None, :] >= tl[:, None] - 1e-12 * dt) * amp[:, None]  # [m, nt]


def simulate_adaptive_lfc(params, candidates, t, *, feedback: str = "ace", load=0.01,
                          t_load=1.0, alpha=1.0, w0=1.0, eps: float = 1e-6, clip=None,
                          policy: str = "raw", median_window: int = 5, flat_eps: float = 0.5,
                          damping: float = 0.9) -> AdaptiveResult:
    """The adaptive policy of Section 6.4.2 on a multi-area LFC system (Case 3: two areas):
    :func:`simulate_adaptive_mimo` on :func:`lfc_state_space` ``(params)``.

    Area i's control ``U_i = sum_n w_n u_{n,i}`` (6.34), ``u_{n,i} = C_n[-ACE_i]``
    (``feedback="ace"``, (6.5)) or ``C_n[-Δf_i]`` (``feedback="df"``), global weights; the cost
    (6.37) over both areas, ``e_inst = sum_i Δf_i^2/2`` (e = -Δf as printed); update as
    :func:`simulate_adaptive_mimo`.  The loads enter at the power-system inputs (the matrix
    ``E``, exactly as in :func:`numeric.lfc.simulate_lfc`): ``load`` scalar (area 1 only) or
    one amplitude per area, steps at ``t_load`` (scalar or per area), held over each sample
    (exact when ``t_load`` is a grid point, else the step starts at the next sample).

    Result: :func:`simulate_adaptive_mimo`'s; ``y`` rows ``ACE_1..m, Δf_1..m, ΔP_tie,1..m``
    (``settings["outputs"]``; Δf in Hz for the K_P models, p.u. for ``"newengland"``).

    Parameters
    ----------
    params : MultiArea or AreaParams
        The areas (:mod:`numeric.lfc`).
    candidates : list
        k controllers used in every area, or one list of k per area.
    t : array_like
        The uniform grid.
    feedback : {"ace", "df"}, optional
        The controllers act on ``-ACE_i`` or on ``-Δf_i`` (keyword only, as all below).
    load : float or sequence of float, optional
        The load step: scalar (area 1 only) or one amplitude per area (p.u. MW).
    t_load : float or sequence of float, optional
        When the load steps (s), scalar or per area.
    alpha, w0, eps, clip, policy, median_window, flat_eps, damping : optional
        The law and the policy, as :func:`simulate_adaptive`.

    Examples
    --------
    With ``alpha = 0`` and one candidate this is the LFC loop of :func:`numeric.lfc.simulate_lfc`:

    >>> from numeric.lfc import nominal, simulate_lfc
    >>> from numeric.simulate import PID
    >>> two, t, pid = nominal("two_area"), np.linspace(0.0, 10.0, 1001), PID(0.3, 0.3, 0.0)
    >>> r = simulate_adaptive_lfc(two, [pid], t, alpha=0.0)
    >>> ref = simulate_lfc("two_area", two, (pid, pid), t)
    >>> df = r.y[:, r.settings["outputs"].index("df1")]
    >>> bool(np.allclose(df, ref.df[:, 0], atol=1e-10))
    True
    """
    if feedback not in ("ace", "df"):
        raise InputError(f"feedback must be 'ace' or 'df', got {feedback!r}")
    ss = lfc_state_space(params)
    m = ss["B"].shape[1]
    t, dt = uniform_grid(t)
    d = _loads(load, t_load, m, t, float(dt))
    meas = list(range(m)) if feedback == "ace" else list(range(m, 2 * m))
    res = simulate_adaptive_mimo(ss["A"], ss["B"], ss["C"], candidates, t, measure=meas,
                                 cost=list(range(m, 2 * m)), E=ss["E"], disturbance=d,
                                 alpha=alpha, w0=w0, eps=eps, clip=clip, policy=policy,
                                 median_window=median_window, flat_eps=flat_eps,
                                 damping=damping)
    res.settings.update(outputs=ss["outputs"], feedback=feedback,
                        load=np.atleast_1d(np.asarray(load, float)).tolist(),
                        t_load=np.atleast_1d(np.asarray(t_load, float)).tolist(),
                        plant="numeric.adaptive.lfc_state_space (numeric.lfc equations)",
                        disturbance="loads at the power-system inputs (matrix E), held per "
                                    "sample")
    return res
