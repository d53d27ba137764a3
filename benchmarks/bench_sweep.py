"""Benchmarks of ``pidkit sweep`` and the speed ratios of issue 15 item 5, in one run (``make
bench``, or ``pytest benchmarks/bench_sweep.py --benchmark-only -o python_files='bench_*.py'``).

Each ratio test times the reference the same way as ours (best of its rounds, after one warm-up
call) and records ``ratio`` (reference time / ours) and the target in ``extra_info`` (shown with
``--benchmark-json``, and printed as one line per test); no assertion on time (the numbers of the
two computations are checked to agree).

- ``sweep_1e6_local`` / ``sweep_1e6_local_cluster_2``: 10^6 Monte Carlo samples of
  ``examples/mass_spring_damper.toml`` (three interval parameters) with its designed PID,
  **stability and Routh margin only** (roots of the generated loop polynomial, batched
  companion-matrix eigenvalues; the vectorised Routh first column), no simulation: a step
  simulation costs ~0.3-1 ms per loop, so 10^6 simulated samples would be 5-15 min on two
  cores.  Chunks of :data:`CHUNK` samples.  Locally in-process, and on a 2-worker
  ``dask.distributed.LocalCluster`` started once for the module (its start-up and the workers'
  warm-up, imports and generated code, are timed apart: ``startup_s``).
  ``samples_per_second`` in ``extra_info``.  The two give the same summary (asserted).
- ``generated_vs_sympy``: the plant file's generated loop-polynomial coefficients (3.19) of
  ``examples/cips.toml`` (the CIPS angle loop, three interval parameters) at 256 parameter
  points, in one vectorised call, against SymPy ``subs(...).evalf()`` of the same expressions
  point by point (target >= 100x); also one point per call, through
  :meth:`numeric.plant.PlantFile.coefficients` (``ratio_one_point``: its argument handling
  dominates) and the generated function alone (``ratio_one_point_generated``).
- ``simulate_vs_forced_response``: :func:`numeric.simulate.simulate` of 64 unity-feedback PID
  loops (plants of orders 2-4, filtered PID on the error, unit step, 20 s, 20,001 points) in
  one call, against python-control: ``closed_loop_tf`` + ``control.forced_response`` loop by
  loop on the same grid (target >= 20x).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from derive import plantfile as dp
from numeric import sweep as sw
from numeric.plant import _generated, load
from numeric.simulate import PID, closed_loop_tf, simulate

REPO = Path(__file__).resolve().parents[1]
MSD = REPO / "examples" / "mass_spring_damper.toml"
CIPS = REPO / "examples" / "cips.toml"
N_SWEEP = 10**6
CHUNK = 65_536
"""Samples per task of the 10^6 sweeps (16 tasks; with the default 4096, 245 tasks, dask's
per-task cost of ~3-10 ms on a busy 2-core machine is a noticeable share of the ~40 ms a
stability-only chunk computes)."""


def _best(fn, rounds: int) -> float:
    fn()  # warm-up, as pytest-benchmark's pedantic(warmup_rounds=1)
    best = float("inf")
    for _ in range(rounds):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _report(benchmark, capsys, line: str, **info) -> None:
    benchmark.extra_info.update(info)
    with capsys.disabled():
        print(f"\n  {benchmark.name}: {line}")


@pytest.fixture(scope="module")
def msd():
    pf = load(MSD)
    return pf, sw.controller_for(pf)


@pytest.fixture(scope="module")
def local_result(msd):
    return {}


def test_sweep_1e6_local(benchmark, msd, local_result, capsys):
    pf, ctl = msd
    res = benchmark.pedantic(sw.sweep, args=(pf,), kwargs={
        "samples": N_SWEEP, "seed": 0, "controller": ctl, "simulate": False,
        "chunk_size": CHUNK}, rounds=2, iterations=1, warmup_rounds=0)
    local_result["summary"] = res.summary
    rate = N_SWEEP / benchmark.stats.stats.min
    _report(benchmark, capsys, f"{rate:,.0f} samples/s (stability + Routh margin, 1 process)",
            samples=N_SWEEP, samples_per_second=rate,
            stable_fraction=res.summary["stable_fraction"])


@pytest.fixture(scope="module")
def cluster_client():
    import logging

    from dask.distributed import Client, LocalCluster

    t0 = time.perf_counter()
    with sw._quiet_dask(), LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
            dashboard_address=None, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
            silence_logs=logging.CRITICAL) as cluster, Client(cluster) as client:
        yield client, time.perf_counter() - t0


def test_sweep_1e6_local_cluster_2(benchmark, msd, cluster_client, local_result, capsys):
    pf, ctl = msd
    client, start = cluster_client
    t0 = time.perf_counter()
    client.run(sw._warm, sw.tasks_for(pf, sw.plan(pf, 1), ctl, simulate=False)[0])
    warm = time.perf_counter() - t0
    with sw._quiet_dask():
        res = benchmark.pedantic(sw.sweep, args=(pf,), kwargs={
            "samples": N_SWEEP, "seed": 0, "controller": ctl, "simulate": False,
            "chunk_size": CHUNK, "client": client}, rounds=2, iterations=1, warmup_rounds=0)
    if "summary" in local_result:
        assert res.summary == local_result["summary"]
    rate = N_SWEEP / benchmark.stats.stats.min
    _report(benchmark, capsys, f"{rate:,.0f} samples/s on 2 workers (start-up {start:.1f} s + "
            f"warm-up {warm:.1f} s apart)", samples=N_SWEEP, samples_per_second=rate,
            startup_s=start + warm, workers=2)


def test_generated_vs_sympy(benchmark, capsys):
    pf = load(CIPS)
    ctl = sw.controller_for(pf)
    pe = pf.expressions
    exprs = dp.loop_coefficients(pe)  # in the parameters and the gain symbols
    rng = np.random.default_rng(0)
    box = pf.box()
    n = 256
    pts = {k: rng.uniform(float(lo), float(hi), n) for k, (lo, hi) in box.items()}
    gains = (ctl.Kp, ctl.Ki, ctl.Kd)
    nominal = {pe.symbol(k): float(v) for k, v in pf.nominal_values().items()}
    g_sym = dict(zip(dp.gain_symbols(), gains, strict=True))

    def ours():
        return pf.coefficients(pts, gains)[2]

    def sympy_loop(count=n):
        out = np.empty((count, len(exprs)))
        for j in range(count):
            sub = {**nominal, **g_sym, **{pe.symbol(k): float(v[j]) for k, v in pts.items()}}
            out[j] = [float(e.subs(sub).evalf()) for e in exprs]
        return out

    got = benchmark.pedantic(ours, rounds=20, iterations=1, warmup_rounds=1)
    ref_t = _best(sympy_loop, 1)
    np.testing.assert_allclose(got, sympy_loop(), rtol=1e-12)
    ratio = ref_t / benchmark.stats.stats.min
    # one point per call: through PlantFile.coefficients (argument handling, stacking) and the
    # generated function itself (plain floats in, the num/den/loop coefficients out)
    one = {k: v[:1] for k, v in pts.items()}
    ours_one = _best(lambda: pf.coefficients(one, gains), 200)
    f = _generated(pe)[0]
    args = [float(one[k][0]) if k in one else float(v) for k, v in pf.nominal_values().items()]
    raw = f(*args, *gains)
    np.testing.assert_allclose([raw["loop"][..., 0, k] for k in range(len(exprs))],
                               sympy_loop(1)[0], rtol=1e-12)
    raw_one = _best(lambda: f(*args, *gains), 1000)
    sympy_one = _best(lambda: sympy_loop(1), 5)
    _report(benchmark, capsys, f"{ratio:,.0f}x SymPy subs().evalf() at {n} points (target >= "
            f"100x); one point per call {sympy_one / ours_one:,.0f}x through "
            f"PlantFile.coefficients, {sympy_one / raw_one:,.0f}x the generated function alone",
            ratio=ratio, ratio_one_point=sympy_one / ours_one,
            ratio_one_point_generated=sympy_one / raw_one, target=100, points=n)


def _loops(B: int = 64):
    """bench_simulate's 64 plants of orders 2..4, with a filtered PID each."""
    from bench_simulate import _plants

    rng = np.random.default_rng(1)
    return _plants(B), [PID(1.0 + 0.2 * rng.random(), 0.5, 0.5, N=20.0) for _ in range(B)]


def test_simulate_vs_forced_response(benchmark, capsys):
    import control

    plants, pids = _loops()
    t = np.linspace(0.0, 20.0, 20_001)
    r = np.ones_like(t)

    def ours():
        return simulate(plants, pids, t, 1.0).y

    def reference():
        out = np.empty((len(plants), t.size))
        for j, ((num, den), pid) in enumerate(zip(plants, pids, strict=True)):
            T_r, _, _ = closed_loop_tf(num, den, pid)
            out[j] = np.asarray(control.forced_response(T_r, t, r).outputs).ravel()
        return out

    y = benchmark.pedantic(ours, rounds=5, iterations=1, warmup_rounds=1)
    ref_t = _best(reference, 3)
    ref = reference()
    assert np.max(np.abs(y - ref)) <= 1e-6 * max(1.0, np.max(np.abs(ref)))
    ratio = ref_t / benchmark.stats.stats.min
    _report(benchmark, capsys, f"{ratio:,.1f}x python-control forced_response on the same 64 "
            "loops (target >= 20x)", ratio=ratio, target=20, loops=len(plants), points=t.size)
