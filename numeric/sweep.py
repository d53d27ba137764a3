"""``pidkit sweep``: Monte Carlo or grid sweeps of a plant file's parameter box, in chunks that
run in-process or as tasks on a ``dask.distributed`` cluster, with identical results.

For a plant file (:mod:`numeric.plant`, ``docs/plant-file.md``) and a PID -- the one its
``[design]``/``[controller]`` gives, exactly as ``pidkit plant analyse`` computes it
(:func:`numeric.plant_analysis.design_gains`), or gains given by the caller -- every sample of the
uncertain parameters gets:

* **closed-loop stability**: the roots of the PID loop's characteristic polynomial ``s den +
  num (Kd s^2 + Kp s + Ki)`` (3.19), whose coefficients come from the code generated from the
  plant file's SymPy expressions (:meth:`numeric.plant.PlantFile.coefficients`, no second
  derivation), found as batched companion-matrix eigenvalues (:func:`numeric.sbl.batch_roots`).
  Stable means every root has ``Re < 0``; ``spectral_abscissa`` is the largest real part
  (``+inf`` where the leading coefficient vanishes).  With a derivative filter ``Kd N s/(s+N)``
  the characteristic polynomial is ``s L0(s) + N L(s)``, ``L`` the generated loop polynomial at
  ``(Kp, Ki, Kd)`` and ``L0`` at ``(Kp, Ki, 0)`` (clear the denominator ``s (s + N)`` of
  ``1 + G C``: ``(s + N) L0 + N Kd s^2 num``);
* the **Routh margin** (our own definition and code; :mod:`derive.routh` does the same array
  symbolically): the smallest entry of the Routh array's first column (Section 5.4,
  (5.22)-(5.30)) of the characteristic polynomial made dimensionless -- divided by its leading
  coefficient and rescaled ``s -> w s`` with ``w = max_k |a_k / a_n|^(1/(n-k))`` (a root-size
  bound), so that every coefficient lies in ``[-1, 1]`` and the margin does not depend on the
  units of time or on the polynomial's scale.  By the Routh-Hurwitz criterion the margin is
  ``> 0`` exactly when the loop is stable, ``0`` on the stability boundary (a zero pivot), and
  negative past it (entries after the first non-positive pivot are not looked at); it is an
  indicator of how close the first column comes to a sign change, not a distance in the
  parameters (roots of very different sizes make it small even for a well-damped loop: compare
  samples of one plant).  It is computed vectorised over the samples in floating point, so near the
  boundary it can disagree with the roots' verdict by rounding: ``routh.disagreements`` counts
  the samples where it does (the stability verdict is the roots');
* for the stable samples, a **batched simulation** of the unit reference step (ideal or
  filtered PID on the error, :func:`numeric.simulate.simulate`, in batches of
  :data:`SIM_BATCH`): step specs (Table 3.4; :func:`numeric.stepspecs.step_specs`, measured
  against the last sample, NaN when unsettled) and the indices (2.32)
  (:func:`numeric.indices.performance_indices`).  The horizon is the one ``plant analyse``
  chooses for the nominal loop (:func:`numeric.plant_analysis.response_grid`: every
  step-response mode of amplitude > 1e-4 decayed below 1e-4, or ``[analysis] horizon``), on
  :data:`SIM_POINTS` points: the simulator discretises exactly, so the coarse grid only affects
  the trapezoidal indices and the interpolated crossing times.  A sample slower than the nominal
  loop may not settle on that horizon (counted: ``simulation.unsettled``; set
  ``[analysis] horizon``).

Statistics (:func:`summarise`): the stable fraction (and the Routh verdict's), and per metric
(``routh_margin``, ``spectral_abscissa`` over all samples; ``overshoot``, ``settling_time``,
``rise_time`` over the settled stable samples; ``IE, ISE, IAE, ITSE, ITAE`` over the simulated
stable samples) the count, the worst case with its sample number and parameters (the largest
value; the smallest for the Routh margin; the largest ``|IE|``), the 5/50/95 percentiles
(``numpy.percentile``, linear) and a histogram of :data:`HIST_BINS` bins over the finite values.

**Samples and chunks.**  Samples are numbered ``0 .. total - 1`` and cut into chunks of
``chunk_size`` (default :data:`CHUNK_SIZE`), each one task.  Monte Carlo: chunk ``i`` draws its
samples, uniform in every uncertain parameter's interval, from ``numpy.random.default_rng(
SeedSequence(seed).spawn(n_chunks)[i])`` (= ``SeedSequence(seed, spawn_key=(i,))``): which
samples exist depends on the seed and the chunk size only, never on the number of workers.
Grid: ``N`` points per uncertain parameter (``linspace`` over its interval, the ends included),
``N^p`` points in C order (the last parameter fastest); chunk ``i`` takes the points numbered
``i*chunk_size ...``.  A chunk is evaluated the same way wherever it runs (:func:`evaluate_chunk`,
one function of its task), and the chunks' results are concatenated in chunk order before any
statistic is taken, so the local run, a ``LocalCluster`` and an existing cluster give bitwise
identical numbers for the same seed and chunk size -- provided the workers run the same code and
libraries on the same kind of CPU (numpy's SIMD paths can round differently elsewhere).

**Execution** (:func:`run_tasks`): in-process (a loop over the chunks, batched numpy within
each), ``workers=N`` on a ``dask.distributed.LocalCluster(n_workers=N, threads_per_worker=1,
processes=True)`` on the loopback interface, ``scheduler=ADDRESS`` on an existing cluster
(``Client(ADDRESS)``), or a ``client`` the caller holds.  No scheduler of our own: dask
distributes the tasks, we only cut and combine.
"""

from __future__ import annotations

import contextlib
import logging
import time
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from derive.errors import InputError
from numeric.plant import PlantFile

__all__ = ["CHUNK_SIZE", "Controller", "MAX_SAMPLES", "SweepPlan", "SweepResult", "ChunkTask",
           "characteristic", "controller_for", "evaluate_chunk", "plan", "routh_margin",
           "run_tasks", "summarise", "sweep", "tasks_for"]

CHUNK_SIZE = 4096
"""Samples per chunk (one task)."""
MAX_SAMPLES = 10**7
"""Most samples of one sweep (Monte Carlo, or ``N^p`` grid points)."""
SIM_POINTS = 2001
"""Time points of the step simulation (the horizon is the nominal loop's, as plant analyse)."""
SIM_BATCH = 256
"""Loops per call of :func:`numeric.simulate.simulate` within a chunk."""
HIST_BINS = 40
PERCENTILES = (5, 50, 95)
MAX_SCATTER = 4000
"""Samples kept for the stability scatter figure (evenly spaced in sample order)."""
CONNECT_TIMEOUT = 10.0
"""Seconds to wait for a ``--scheduler`` to answer."""

MARGINS = ("routh_margin", "spectral_abscissa")
SPECS = ("overshoot", "settling_time", "rise_time")
INDICES = ("IE", "ISE", "IAE", "ITSE", "ITAE")  # numeric.indices.INDEX_NAMES (2.32)
METRICS = MARGINS + SPECS + INDICES
WORST = {"routh_margin": "min", "IE": "max_abs"}  # else "max"
UNITS = {"routh_margin": "", "spectral_abscissa": "1/s", "overshoot": "%", "settling_time": "s",
         "rise_time": "s"}


# --------------------------------------------------------------------------------------------
# the controller


@dataclass(frozen=True)
class Controller:
    """The PID ``Kp + Ki/s + Kd s`` (``N``: ``Kd N s/(s + N)``) and where it comes from
    (``qrawcp``: the file's design; ``controller``: the file's ``[controller]``; ``given``)."""

    Kp: float
    Ki: float
    Kd: float = 0.0
    N: float | None = None
    source: str = "given"

    def to_json(self) -> dict:
        """``{"Kp", "Ki", "Kd", "N", "source"}`` (JSON-ready)."""
        return {"Kp": self.Kp, "Ki": self.Ki, "Kd": self.Kd, "N": self.N, "source": self.source}


def controller_for(pf: PlantFile, Kp=None, Ki=None, Kd=None, N=None) -> Controller:
    """The sweep's PID: the given gains (``Kp`` and ``Ki`` both, ``Kd`` default 0), else the
    file's design or ``[controller]`` as ``pidkit plant analyse`` computes it; ``N`` adds the
    derivative filter.  One-line :class:`InputError` when there is none.

    Parameters
    ----------
    pf : PlantFile
        The plant file.
    Kp, Ki, Kd : float, optional
        Given gains (``Kp`` and ``Ki`` together; ``Kd`` default 0).
    N : float, optional
        The derivative filter ``Kd N s/(s + N)``.

    Examples
    --------
    >>> from numeric.plant import from_mapping
    >>> pf = from_mapping({"plant": {"num": "1", "den": "s*(s + a)"},
    ...                    "parameters": {"a": {"nominal": 1, "interval": [0.5, 2]}},
    ...                    "controller": {"Kp": 2, "Ki": 1}})
    >>> controller_for(pf), controller_for(pf, Kp=1.0, Ki=0.5).source
    (Controller(Kp=2.0, Ki=1.0, Kd=0.0, N=None, source='controller'), 'given')
    """
    from numeric.validate import finite

    if N is not None:
        N = finite(N, "N")
        if not N > 0:
            raise InputError(f"the derivative filter N must be positive, got {N:g}")
    if Kp is not None or Ki is not None or Kd is not None:
        if Kp is None or Ki is None:
            raise InputError("give both --kp and --ki (and optionally --kd) for a PID of your "
                             "own, or none to use the plant file's design")
        gains = [finite(g, n) for g, n in ((Kp, "Kp"), (Ki, "Ki"), (Kd or 0.0, "Kd"))]
        return Controller(*gains, N=N, source="given")
    from numeric.plant_analysis import design_gains

    gains, design = design_gains(pf)
    if gains is None:
        raise InputError(f"{pf.source}: no controller: the QRAWCP design failed "
                         f"({design['error']}); give --kp --ki [--kd]")
    return Controller(*(float(g) for g in gains), N=N, source=design["source"])


# --------------------------------------------------------------------------------------------
# the plan: samples and chunks


@dataclass(frozen=True)
class SweepPlan:
    """Which samples, cut into which chunks (see the module docstring)."""

    method: str  # "monte-carlo" | "grid"
    names: tuple[str, ...]
    lo: tuple[float, ...]
    hi: tuple[float, ...]
    total: int
    seed: int | None
    chunk_size: int
    points_per_parameter: int | None = None

    @property
    def n_chunks(self) -> int:
        return -(-self.total // self.chunk_size)

    def chunk_range(self, i: int) -> tuple[int, int]:
        """The sample numbers ``[start, stop)`` of chunk ``i``.

        Parameters
        ----------
        i : int
            The chunk number.
        """
        a = i * self.chunk_size
        return a, min(self.total, a + self.chunk_size)

    def points(self, i: int) -> np.ndarray:
        """The parameter values ``[n, p]`` of chunk ``i`` (columns in :attr:`names` order).

        Parameters
        ----------
        i : int
            The chunk number (``0 .. n_chunks - 1``).
        """
        a, b = self.chunk_range(i)
        lo, hi = np.asarray(self.lo), np.asarray(self.hi)
        if self.method == "monte-carlo":
            rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(i,)))
            return rng.uniform(lo, hi, size=(b - a, len(self.names)))
        n = self.points_per_parameter
        axes = [np.linspace(x, y, n) for x, y in zip(lo, hi, strict=True)]
        idx = np.unravel_index(np.arange(a, b), (n,) * len(self.names))
        return np.stack([ax[j] for ax, j in zip(axes, idx, strict=True)], axis=1)

    def to_json(self) -> dict:
        """The plan as JSON-ready values, with how the samples are drawn."""
        how = ("uniform in each interval; chunk i from numpy default_rng(SeedSequence(seed)"
               ".spawn(chunks)[i])" if self.method == "monte-carlo" else
               "linspace over each interval (ends included), C order: the last parameter "
               "fastest")
        return {"method": self.method, "samples": self.total, "seed": self.seed,
                "points_per_parameter": self.points_per_parameter,
                "chunk_size": self.chunk_size, "chunks": self.n_chunks,
                "parameters": {k: [a, b] for k, a, b in zip(self.names, self.lo, self.hi,
                                                            strict=True)},
                "how": how}


def _count(value, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{what} must be a whole number, got {value!r}")
    value = int(value)
    if value <= 0:
        raise InputError(f"{what} must be positive, got {value}")
    return value


def plan(pf: PlantFile, samples: int | None = None, grid: int | None = None, seed: int = 0,
         chunk_size: int = CHUNK_SIZE) -> SweepPlan:
    """The :class:`SweepPlan` of ``samples`` Monte Carlo points or a grid of ``grid`` points per
    uncertain parameter (one of the two; neither: ``[analysis] samples`` Monte Carlo points).

    Parameters
    ----------
    pf : PlantFile
        The plant file.
    samples : int, optional
        Monte Carlo sample count.
    grid : int, optional
        Grid points per uncertain parameter.
    seed : int, optional
        The Monte Carlo seed.
    chunk_size : int, optional
        Samples per chunk (task).

    Examples
    --------
    A grid of 5 values of ``a`` in chunks of 2:

    >>> from numeric.plant import from_mapping
    >>> pf = from_mapping({"plant": {"num": "1", "den": "s*(s + a)"},
    ...                    "parameters": {"a": {"nominal": 1, "interval": [0.5, 2]}},
    ...                    "controller": {"Kp": 2, "Ki": 1}})
    >>> p = plan(pf, grid=5, chunk_size=2)
    >>> p.n_chunks, p.chunk_range(2), p.points(2).tolist()
    (3, (4, 5), [[2.0]])
    """
    box = pf.box()
    if not box:
        raise InputError(f"{pf.source}: no uncertain parameter: give at least one parameter an "
                         "interval [lo, hi] with lo < hi to sweep")
    if samples is not None and grid is not None:
        raise InputError("give --samples or --grid, not both")
    chunk_size = _count(chunk_size, "the chunk size")
    names = tuple(box)
    lo = tuple(float(v[0]) for v in box.values())
    hi = tuple(float(v[1]) for v in box.values())
    if grid is not None:
        n = _count(grid, "the grid size (--grid N)")
        if n < 2:
            raise InputError("--grid N needs N >= 2 points per parameter (the interval ends)")
        total = n ** len(names)
        if total > MAX_SAMPLES:
            raise InputError(f"--grid {n} over {len(names)} parameters is {total} points (at "
                             f"most {MAX_SAMPLES})")
        return SweepPlan("grid", names, lo, hi, total, None, chunk_size, n)
    total = _count(pf.analysis.samples if samples is None else samples,
                   "the number of samples (--samples N)")
    if total > MAX_SAMPLES:
        raise InputError(f"--samples {total}: at most {MAX_SAMPLES}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not \
            0 <= int(seed) < 2**63:
        raise InputError(f"the seed must be a whole number in 0..2^63-1, got {seed!r}")
    return SweepPlan("monte-carlo", names, lo, hi, total, int(seed), chunk_size)


# --------------------------------------------------------------------------------------------
# per-sample computations


def characteristic(pf: PlantFile, points: dict, ctl: Controller) -> np.ndarray:
    """The closed-loop characteristic polynomial at ``points`` ``{name: array}``, ``[n, d+1]``
    constant term first: the generated loop polynomial (3.19), or ``s L0 + N L`` with the
    derivative filter (module docstring).

    Parameters
    ----------
    pf : PlantFile
        The plant file.
    points : dict of str to array_like
        Parameter name -> values (missing names at nominal).
    ctl : Controller
        The PID.

    Examples
    --------
    ``s (s^2 + a s) + 2 s + 1``, constant first:

    >>> from numeric.plant import from_mapping
    >>> pf = from_mapping({"plant": {"num": "1", "den": "s*(s + a)"},
    ...                    "parameters": {"a": {"nominal": 1, "interval": [0.5, 2]}},
    ...                    "controller": {"Kp": 2, "Ki": 1}})
    >>> characteristic(pf, {"a": np.array([0.5, 2.0])}, controller_for(pf)).tolist()
    [[1.0, 2.0, 0.5, 1.0], [1.0, 2.0, 2.0, 1.0]]
    """
    loop = pf.coefficients(points, (ctl.Kp, ctl.Ki, ctl.Kd))[2]
    if ctl.N is None:
        return loop
    loop0 = pf.coefficients(points, (ctl.Kp, ctl.Ki, 0.0))[2]
    out = np.zeros((loop.shape[0], loop.shape[1] + 1))
    out[:, 1:] = loop0
    out[:, :-1] += ctl.N * loop
    return out


#: |pivot| below this (on the array of the rescaled monic polynomial) counts as 0
_PIVOT_TOL = 1e-12


def routh_margin(coeffs: np.ndarray) -> np.ndarray:
    """The Routh margin (module docstring) of each row of ``coeffs`` (constant term first):
    the smallest first-column entry of the Routh array of the normalised polynomial, entries
    after the first non-positive pivot ignored; ``-inf`` where the leading coefficient is 0 or
    a coefficient is not finite.  Our own vectorised code (the symbolic array:
    :func:`derive.routh.routh_array`).

    Parameters
    ----------
    coeffs : ndarray
        ``[n, d + 1]`` polynomial coefficients, constant term first.

    Examples
    --------
    ``s^2 + 2 s + 1`` scaled by ``w = 2``: ``s^2 + s + 1/4``, first column ``1, 1, 1/4``;
    ``s^2 - s + 1`` is unstable:

    >>> routh_margin(np.array([[1.0, 2.0, 1.0], [1.0, -1.0, 1.0]])).tolist()
    [0.25, -1.0]
    """
    c = np.asarray(coeffs, dtype=float)
    N, m = c.shape
    n = m - 1
    out = np.full(N, -np.inf)
    with np.errstate(all="ignore"):
        lead = c[:, -1]
        ok = np.isfinite(c).all(axis=1) & (lead != 0)
        if n == 0 or not ok.any():
            out[ok] = 1.0
            return out
        a = c[ok, ::-1] / lead[ok, None]  # monic, highest power first: a[:, k] of s^(n-k)
        k = np.arange(1, n + 1)
        w = np.max(np.abs(a[:, 1:]) ** (1.0 / k), axis=1)
        w = np.where(w > 0, w, 1.0)  # s^n: nothing to scale
        b = a / w[:, None] ** np.arange(n + 1)  # coefficients of the polynomial in s/w
        width = n // 2 + 1
        r0 = np.zeros((b.shape[0], width + 1))
        r1 = np.zeros((b.shape[0], width + 1))
        r0[:, :len(b[0, 0::2])] = b[:, 0::2]
        r1[:, :len(b[0, 1::2])] = b[:, 1::2]
        margin = np.ones(b.shape[0])  # the leading entry, 1
        alive = np.ones(b.shape[0], dtype=bool)
        for _ in range(n):
            # a pivot within rounding of 0 (the entries of the rescaled array are O(1)) is 0:
            # the margin is then 0 and the rows after it are not formed, whatever the sign
            # rounding gave (a rescaled copy of the same polynomial gives the same margin)
            p = np.where(np.abs(r1[:, 0]) < _PIVOT_TOL, 0.0, r1[:, 0])
            margin = np.where(alive, np.minimum(margin, p), margin)
            alive &= p > 0
            nxt = np.zeros_like(r0)
            nxt[:, :-1] = (p[:, None] * r0[:, 1:] - r0[:, :1] * r1[:, 1:]) / np.where(
                alive, p, 1.0)[:, None]
            r0, r1 = r1, nxt
        out[ok] = margin
    return out


@dataclass(frozen=True)
class ChunkTask:
    """Everything one chunk needs (picklable: dask sends it to a worker)."""

    pf: PlantFile
    plan: SweepPlan
    index: int
    controller: Controller
    simulate: bool
    horizon: float | None
    n_time: int
    gen_dir: str | None = None


def _polys(row_low: np.ndarray) -> list[float]:
    """Coefficients constant first -> highest first, structural leading zeros removed."""
    hi = np.trim_zeros(row_low[::-1], "f")
    return hi.tolist() if hi.size else [0.0]


def _simulate_stable(task: ChunkTask, num: np.ndarray, den: np.ndarray, which: np.ndarray,
                     out: dict) -> None:
    """Step responses of the samples ``which`` (indices into the chunk), in batches; specs and
    indices into ``out``."""
    from numeric.indices import performance_indices
    from numeric.simulate import PID, simulate
    from numeric.stepspecs import step_specs

    ctl = task.controller
    pid = PID(ctl.Kp, ctl.Ki, ctl.Kd, N=ctl.N)
    t = np.linspace(0.0, task.horizon, task.n_time)
    for a in range(0, which.size, SIM_BATCH):
        idx = which[a:a + SIM_BATCH]
        plants = [(_polys(num[j]), _polys(den[j])) for j in idx]
        try:
            res = simulate(plants, pid, t)
            y, e = res.y, res.e
        except InputError:  # one ill-posed loop: the others one by one
            y = np.full((idx.size, t.size), np.nan)
            e = np.full((idx.size, t.size), np.nan)
            for q, p in enumerate(plants):
                try:
                    r = simulate(p, pid, t)
                except InputError:
                    continue
                y[q], e[q] = r.y[0], r.e[0]
        fin = np.isfinite(y).all(axis=1) & np.isfinite(e).all(axis=1)
        out["simulated"][idx] = fin
        if not fin.any():
            continue
        sp = step_specs(t, y[fin], r=1.0, unsettled="nan")
        ix = performance_indices(t, e[fin])
        good = idx[fin]
        out["settled"][good] = sp["settled"]
        for k in SPECS:
            out[k][good] = sp[k]
        for k in INDICES:
            out[k][good] = ix[k]


def evaluate_chunk(task: ChunkTask) -> dict[str, np.ndarray]:
    """The per-sample results of one chunk: ``params`` ``[n, p]``, ``stable``, the
    :data:`MARGINS` and, when the task simulates, ``simulated``, ``settled`` (bools), the
    :data:`SPECS` and :data:`INDICES` (NaN where not computed).  A pure function of ``task``
    (the same numbers in any process).

    Parameters
    ----------
    task : ChunkTask
        The chunk.

    Examples
    --------
    >>> from numeric.plant import from_mapping
    >>> pf = from_mapping({"plant": {"num": "1", "den": "s*(s + a)"},
    ...                    "parameters": {"a": {"nominal": 1, "interval": [0.5, 2]}},
    ...                    "controller": {"Kp": 2, "Ki": 1}})
    >>> p = plan(pf, grid=5, chunk_size=2)
    >>> [task] = tasks_for(pf, p, controller_for(pf), simulate=False)[:1]
    >>> evaluate_chunk(task)["stable"].tolist()         # a = 0.5 is on the boundary (2a = 1)
    [False, True]
    """
    ctx = contextlib.nullcontext()
    if task.gen_dir:
        from derive import codegen

        ctx = codegen.use_gen_dir(task.gen_dir)
    # non-finite values are data here (an unstable or degenerate sample), never a warning
    with ctx, np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        from numeric.sbl import batch_roots

        pf, ctl = task.pf, task.controller
        x = task.plan.points(task.index)
        n = x.shape[0]
        pts = {k: x[:, j] for j, k in enumerate(task.plan.names)}
        charp = characteristic(pf, pts, ctl)
        roots = batch_roots(charp[:, ::-1])
        re = np.where(np.isnan(roots.real), np.inf, roots.real)
        sa = re.max(axis=1) if re.shape[1] else np.full(n, -np.inf)
        stable = sa < 0
        margin = routh_margin(charp)
        out: dict[str, np.ndarray] = {"params": x, "stable": stable, "routh_margin": margin,
                                      "spectral_abscissa": sa}
        if task.simulate:  # (no arrays of NaN and False to send back otherwise)
            out["simulated"] = np.zeros(n, dtype=bool)
            out["settled"] = np.zeros(n, dtype=bool)
            for k in SPECS + INDICES:
                out[k] = np.full(n, np.nan)
            if stable.any():
                num, den, _ = pf.coefficients(pts)
                _simulate_stable(task, num, den, np.flatnonzero(stable), out)
    return out


# --------------------------------------------------------------------------------------------
# execution


def tasks_for(pf: PlantFile, sweep_plan: SweepPlan, ctl: Controller, *, simulate: bool = True,
              horizon: float | None = None, n_time: int = SIM_POINTS,
              gen_dir: str | None = None) -> list[ChunkTask]:
    """One :class:`ChunkTask` per chunk of ``sweep_plan``, in chunk order.

    Parameters
    ----------
    pf : PlantFile
        The plant file.
    sweep_plan : SweepPlan
        The samples and chunks (:func:`plan`).
    ctl : Controller
        The PID.
    simulate : bool, optional
        Simulate the stable samples' step responses (keyword only, as all below).
    horizon : float, optional
        The simulation horizon (s); default from the nominal loop.
    n_time : int, optional
        Time points of a simulation.
    gen_dir : str, optional
        The folder of generated code for the workers.
    """
    return [ChunkTask(pf, sweep_plan, i, ctl, simulate, horizon, n_time, gen_dir)
            for i in range(sweep_plan.n_chunks)]


@contextlib.contextmanager
def _quiet_dask():
    """distributed's INFO/WARNING log lines and its warnings off the terminal (the command's
    output is its result, or one error line)."""
    names = ("distributed", "tornado", "asyncio")
    levels = {n: logging.getLogger(n).level for n in names}
    for n in names:
        logging.getLogger(n).setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    finally:
        for n, lv in levels.items():
            logging.getLogger(n).setLevel(lv)


def _warm(task: ChunkTask) -> bool:
    """On a worker, before the chunks: the imports and the generated code (startup, not
    compute: timed apart)."""
    import numeric.indices
    import numeric.sbl
    import numeric.simulate
    import numeric.stepspecs  # noqa: F401

    ctx = contextlib.nullcontext()
    if task.gen_dir:
        from derive import codegen

        ctx = codegen.use_gen_dir(task.gen_dir)
    with ctx:
        task.pf.coefficients({})
    return True


def _gather(client, tasks: list[ChunkTask]) -> tuple[list[dict], float, float]:
    """The chunks' results in task (chunk) order, the warm-up and the compute time."""
    t0 = time.perf_counter()
    if tasks:
        client.run(_warm, tasks[0])
    t1 = time.perf_counter()
    futures = client.map(evaluate_chunk, tasks, pure=False)
    res = client.gather(futures)
    return res, t1 - t0, time.perf_counter() - t1


def run_tasks(tasks: list[ChunkTask], *, workers: int | None = None,
              scheduler: str | None = None, client=None,
              timeout: float | None = None) -> tuple[list[dict], dict]:
    """Evaluate the chunks: in-process, on a ``LocalCluster`` of ``workers`` processes, on the
    cluster at ``scheduler``, or on ``client``.  Returns ``(results in chunk order,
    execution info)``.

    Parameters
    ----------
    tasks : list of ChunkTask
        The chunks (:func:`tasks_for`).
    workers : int, optional
        Run on a ``LocalCluster`` of this many processes (keyword only, as all below).
    scheduler : str, optional
        The address of an existing cluster's scheduler.
    client : distributed.Client, optional
        An existing client.
    timeout : float, optional
        Seconds to wait connecting to ``scheduler``.

    Examples
    --------
    >>> from numeric.plant import from_mapping
    >>> pf = from_mapping({"plant": {"num": "1", "den": "s*(s + a)"},
    ...                    "parameters": {"a": {"nominal": 1, "interval": [0.5, 2]}},
    ...                    "controller": {"Kp": 2, "Ki": 1}})
    >>> tasks = tasks_for(pf, plan(pf, grid=5, chunk_size=2), controller_for(pf), simulate=False)
    >>> results, info = run_tasks(tasks)                # in-process
    >>> len(results), info["mode"]
    (3, 'local')
    """
    given = sum(v is not None for v in (workers, scheduler, client))
    if given > 1:
        raise InputError("give --workers or --scheduler, not both")
    t0 = time.perf_counter()
    if client is not None:
        res, warm, compute = _gather(client, tasks)
        return res, {"mode": "client", "workers": len(client.scheduler_info()["workers"]),
                     "startup_s": warm, "compute_s": compute}
    if workers is None and scheduler is None:
        res = [evaluate_chunk(t) for t in tasks]
        return res, {"mode": "local", "workers": 1, "startup_s": 0.0,
                     "compute_s": time.perf_counter() - t0}
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as exc:  # pragma: no cover - dask is in requirements.lock
        raise InputError(f"--workers/--scheduler need dask.distributed ({exc})") from None
    with _quiet_dask():
        if workers is not None:
            workers = _count(workers, "the number of workers (--workers N)")
            with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                              host="127.0.0.1", dashboard_address=None,
                              scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                              silence_logs=logging.CRITICAL) as cluster, Client(cluster) as c:
                t1 = time.perf_counter()
                res, warm, compute = _gather(c, tasks)
                return res, {"mode": "LocalCluster", "workers": workers,
                             "address": cluster.scheduler_address,
                             "startup_s": t1 - t0 + warm, "compute_s": compute}
        if not isinstance(scheduler, str) or not scheduler.strip():
            raise InputError("--scheduler needs an address, e.g. tcp://127.0.0.1:8786")
        wait = CONNECT_TIMEOUT if timeout is None else timeout
        try:
            c = Client(scheduler, timeout=wait)
        except (OSError, TimeoutError, ValueError) as exc:
            why = " ".join(str(exc).split()) or type(exc).__name__
            raise InputError(f"cannot reach the dask scheduler at {scheduler} within {wait:g} s "
                             f"({why[:200]})") from None
        with c:
            t1 = time.perf_counter()
            n_workers = len(c.scheduler_info()["workers"])
            if n_workers == 0:
                raise InputError(f"the dask scheduler at {scheduler} has no workers")
            res, warm, compute = _gather(c, tasks)
            return res, {"mode": "scheduler", "workers": n_workers, "address": scheduler,
                         "startup_s": t1 - t0 + warm, "compute_s": compute}


# --------------------------------------------------------------------------------------------
# combining and statistics


def combine(results: list[dict]) -> dict[str, np.ndarray]:
    """The chunks' arrays concatenated in chunk order, with ``routh_stable`` (margin > 0)
    and, for a sweep without simulation, ``simulated``/``settled`` all False."""
    if not results:
        raise InputError("nothing to combine (no chunk)")
    out = {k: np.concatenate([r[k] for r in results]) for k in results[0]}
    out["routh_stable"] = out["routh_margin"] > 0
    for k in ("simulated", "settled"):
        out.setdefault(k, np.zeros(out["stable"].size, dtype=bool))
    return out


def _metric(arrays: dict, name: str, mask: np.ndarray, names: tuple[str, ...]) -> dict:
    v = arrays.get(name)
    if v is None:  # not computed (no simulation)
        v = np.full(mask.size, np.nan)
    sel = mask & ~np.isnan(v)
    how = WORST.get(name, "max")
    out: dict[str, Any] = {"count": int(sel.sum()), "unit": UNITS.get(name, ""),
                           "worst_is": {"min": "smallest", "max": "largest",
                                        "max_abs": "largest |value|"}[how]}
    if not sel.any():
        out.update({"worst": None, "percentiles": None, "mean": None, "histogram": None})
        return out
    idx = np.flatnonzero(sel)
    vals = v[idx]
    key = -vals if how == "min" else (np.abs(vals) if how == "max_abs" else vals)
    j = int(idx[int(np.argmax(key))])  # the first sample of the worst value
    out["worst"] = {"value": float(v[j]), "sample": j,
                    "parameters": {k: float(arrays["params"][j, q]) for q, k in
                                   enumerate(names)}}
    fin = vals[np.isfinite(vals)]
    out["finite"] = int(fin.size)
    if fin.size:
        pc = np.percentile(fin, PERCENTILES)
        out["percentiles"] = {f"p{p}": float(x) for p, x in zip(PERCENTILES, pc, strict=True)}
        out["mean"] = float(np.mean(fin))
        lo, hi = float(fin.min()), float(fin.max())
        pad = 1e-9 * max(abs(lo), abs(hi), 1e-300)  # (nearly) one value: a narrow range
        if hi - lo < pad:
            lo, hi = lo - pad, hi + pad
        counts, edges = np.histogram(fin, bins=HIST_BINS, range=(lo, hi))
        out["histogram"] = {"edges": edges.tolist(), "counts": counts.tolist()}
    else:
        out.update({"percentiles": None, "mean": None, "histogram": None})
    return out


def summarise(arrays: dict, names: tuple[str, ...]) -> dict:
    """The statistics of the module docstring from the combined per-sample arrays.

    Parameters
    ----------
    arrays : dict of str to ndarray
        The per-sample arrays (:func:`combine`).
    names : tuple of str
        The uncertain parameters' names (the columns of ``arrays["params"]``).

    Examples
    --------
    >>> from numeric.plant import from_mapping
    >>> pf = from_mapping({"plant": {"num": "1", "den": "s*(s + a)"},
    ...                    "parameters": {"a": {"nominal": 1, "interval": [0.5, 2]}},
    ...                    "controller": {"Kp": 2, "Ki": 1}})
    >>> p = plan(pf, grid=5, chunk_size=2)
    >>> results, _ = run_tasks(tasks_for(pf, p, controller_for(pf), simulate=False))
    >>> stats = summarise(combine(results), p.names)
    >>> stats["samples"], stats["stable"], stats["routh"]["disagreements"]
    (5, 4, 0)
    """
    total = int(arrays["stable"].size)
    stable = arrays["stable"]
    rs = arrays["routh_margin"] > 0
    sim = arrays["simulated"]
    settled = arrays["settled"]
    everything = np.ones(total, dtype=bool)
    masks = {**{k: everything for k in MARGINS}, **{k: settled for k in SPECS},
             **{k: sim for k in INDICES}}
    return {
        "samples": total,
        "stable": int(stable.sum()),
        "stable_fraction": float(stable.sum() / total),
        "routh": {"stable_fraction": float(rs.sum() / total),
                  "disagreements": int((rs != stable).sum()),
                  "note": "the Routh margin's sign (floating point) vs the roots' verdict"},
        "simulated": int(sim.sum()),
        "settled": int(settled.sum()),
        "metrics": {k: _metric(arrays, k, masks[k], names) for k in METRICS},
    }


# --------------------------------------------------------------------------------------------
# entry point


@dataclass
class SweepResult:
    """A sweep: its plan, controller, simulation settings, the per-sample ``arrays`` (combined
    in chunk order), the ``summary`` (:func:`summarise`) and how it ran (``execution``,
    ``timings``: not part of the numbers, they differ between runs)."""

    plan: SweepPlan
    controller: Controller
    simulation: dict
    arrays: dict
    summary: dict
    execution: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    plant: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        """The sweep as JSON-ready values: plan, controller, simulation settings, the
        summary's statistics, execution and timings (the per-sample arrays left out)."""
        return {"command": "sweep", "plant": self.plant, "sampling": self.plan.to_json(),
                "controller": self.controller.to_json(), "simulation": self.simulation,
                **self.summary, "execution": self.execution, "timings": self.timings}


def _horizon(pf: PlantFile, ctl: Controller) -> tuple[float, str]:
    """The nominal loop's step-response horizon as ``plant analyse`` chooses it."""

    from numeric.plant_analysis import response_grid
    from numeric.simulate import PID, closed_loop_tf

    num, den = pf.as_floats()
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        T_r, _, _ = closed_loop_tf(num, den, PID(ctl.Kp, ctl.Ki, ctl.Kd, N=ctl.N))
        t, how = response_grid(pf, T_r)
    return float(t[-1]), how


def sweep(pf: PlantFile, *, samples: int | None = None, grid: int | None = None, seed: int = 0,
          controller: Controller | None = None, simulate: bool = True,
          chunk_size: int = CHUNK_SIZE, n_time: int = SIM_POINTS, workers: int | None = None,
          scheduler: str | None = None, client=None) -> SweepResult:
    """Sweep the plant file's parameter box (module docstring).  ``controller``: default the
    file's (:func:`controller_for`); ``simulate=False``: stability and Routh margin only.

    Parameters
    ----------
    pf : PlantFile
        The plant file.
    samples : int, optional
        Monte Carlo sample count (keyword only, as all below).
    grid : int, optional
        Grid points per uncertain parameter.
    seed : int, optional
        The Monte Carlo seed.
    controller : Controller, optional
        The PID (default :func:`controller_for` of the file).
    simulate : bool, optional
        Simulate the stable samples' step responses.
    chunk_size : int, optional
        Samples per chunk.
    n_time : int, optional
        Time points of a simulation.
    workers : int, optional
        Run on a ``LocalCluster`` of this many processes.
    scheduler : str, optional
        The address of an existing cluster's scheduler.
    client : distributed.Client, optional
        An existing client.

    Returns
    -------
    SweepResult

    Examples
    --------
    ``s^3 + a s^2 + 2 s + 1`` is stable for ``a > 1/2`` (Routh): of the grid 0.5 .. 2, four
    of five values.

    >>> from numeric.plant import from_mapping
    >>> pf = from_mapping({"plant": {"num": "1", "den": "s*(s + a)"},
    ...                    "parameters": {"a": {"nominal": 1, "interval": [0.5, 2]}},
    ...                    "controller": {"Kp": 2, "Ki": 1}})
    >>> result = sweep(pf, grid=5, simulate=False)
    >>> result.summary["stable_fraction"], result.plan.method
    (0.8, 'grid')
    """
    t0 = time.perf_counter()
    sp = plan(pf, samples, grid, seed, chunk_size)
    if workers is not None:
        workers = _count(workers, "the number of workers (--workers N)")
    if sum(v is not None for v in (workers, scheduler, client)) > 1:
        raise InputError("give --workers or --scheduler, not both")
    ctl = controller or controller_for(pf)
    n_time = _count(n_time, "the number of time points")
    if n_time < 3:
        raise InputError("the simulation needs at least 3 time points")
    sim_info: dict[str, Any] = {"simulated": bool(simulate)}
    horizon = None
    if simulate:
        from numeric.simulate import PID
        from numeric.simulate import simulate as run_sim

        horizon, how = _horizon(pf, ctl)
        try:  # a loop the simulator refuses (e.g. an ideal derivative on a biproper plant)
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                run_sim(pf.as_floats(), PID(ctl.Kp, ctl.Ki, ctl.Kd, N=ctl.N),
                        np.linspace(0.0, horizon, 3))
        except InputError as exc:
            simulate = False
            sim_info.update({"simulated": False, "reason": str(exc)})
        else:
            sim_info.update({
                "horizon": horizon, "n_time": n_time, "dt": horizon / (n_time - 1),
                "grid": how + f"; the sweep uses {n_time} points on it",
                "loop": "unit reference step, PID on the error "
                        + ("(ideal derivative)" if ctl.N is None else f"(filter N = {ctl.N:g})"),
                "which": "the stable samples"})
    gen_dir = None
    if workers is not None:
        from derive import codegen

        gen_dir = str(codegen.gen_dir())
    tasks = tasks_for(pf, sp, ctl, simulate=simulate, horizon=horizon, n_time=n_time,
                      gen_dir=gen_dir)
    pf.coefficients({})  # generate (or load) the code once, before any worker needs it
    t1 = time.perf_counter()
    results, execution = run_tasks(tasks, workers=workers, scheduler=scheduler, client=client)
    t2 = time.perf_counter()
    arrays = combine(results)
    summary = summarise(arrays, sp.names)
    if simulate:
        sim_info["unsettled"] = int(summary["simulated"] - summary["settled"])
        sim_info["not_simulated"] = int(summary["stable"] - summary["simulated"])
    t3 = time.perf_counter()
    execution["samples_per_second"] = sp.total / max(execution["compute_s"], 1e-9)
    timings = {"prepare_s": t1 - t0, "run_s": t2 - t1, "statistics_s": t3 - t2,
               "total_s": t3 - t0}
    plant = {"name": pf.name, "source": pf.source,
             "uncertain": {k: [float(a), float(b)] for k, (a, b) in pf.box().items()},
             "nominal": {k: float(v) for k, v in pf.nominal_values().items()}}
    return SweepResult(sp, ctl, sim_info, arrays, summary, execution, timings, plant)
