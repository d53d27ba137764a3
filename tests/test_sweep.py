"""``numeric.sweep`` and ``pidkit sweep``: the sweep kernel against independent computations,
grid vs Monte Carlo, worst cases re-simulated alone, local == dask LocalCluster, the CLI."""

from __future__ import annotations

import json
import math
import socket
from pathlib import Path

import numpy as np
import pytest
import sympy
from hypothesis import given
from hypothesis import strategies as st

from derive.errors import InputError
from derive.routh import routh_array
from numeric import sweep as sw
from numeric.indices import performance_indices
from numeric.margins import pid_loop
from numeric.plant import load
from numeric.simulate import PID, simulate
from numeric.stepspecs import step_specs
from reports import cli

REPO = Path(__file__).resolve().parents[1]
MSD = REPO / "examples" / "mass_spring_damper.toml"
# m s^3 + c s^2 + (k + KP) s + KI: Hurwitz iff m, c, k + KP, KI > 0 and c (k + KP) > m KI;
# with these gains the box {m in [0.5, 2], c in [0.2, 0.6], k in [0.8, 1.2]} is partly unstable
KP, KI = 1.0, 0.5


@pytest.fixture(autouse=True)
def _isolated(tmp_path, monkeypatch):
    monkeypatch.setenv("PIDKIT_CACHE_DIR", str(tmp_path / "cache"))


@pytest.fixture(scope="module")
def msd():
    return load(MSD)


def _given(pf):
    return sw.controller_for(pf, KP, KI, 0.0)


def _exact_fraction() -> float:
    """The stable volume fraction of the box for (KP, KI), by quadrature (independent of the
    sweep): P(m < c (k + KP) / KI) with m uniform on [0.5, 2]."""
    import scipy.integrate

    def inner(k, c):
        return min(1.0, max(0.0, (c * (k + KP) / KI - 0.5) / 1.5))

    val, err = scipy.integrate.dblquad(inner, 0.2, 0.6, 0.8, 1.2, epsabs=1e-10, epsrel=1e-10)
    assert err < 1e-8
    return val / (0.4 * 0.4)


# --------------------------------------------------------------------------------------------
# the kernel against independent computations


def test_stability_matches_the_analytic_condition(msd):
    res = sw.sweep(msd, samples=20_000, seed=7, controller=_given(msd), simulate=False,
                   chunk_size=4096)
    x = res.arrays["params"]
    m, c, k = x[:, 0], x[:, 1], x[:, 2]
    lhs, rhs = c * (k + KP), m * KI
    analytic = (m > 0) & (c > 0) & (k + KP > 0) & (lhs > rhs)
    clear = np.abs(lhs - rhs) > 1e-9 * np.maximum(lhs, rhs)  # not on the boundary to rounding
    assert clear.sum() >= 19_990
    np.testing.assert_array_equal(res.arrays["stable"][clear], analytic[clear])
    assert res.summary["routh"]["disagreements"] == 0
    exact = _exact_fraction()
    frac = res.summary["stable_fraction"]
    sd = math.sqrt(exact * (1 - exact) / 20_000)
    assert 0.3 < exact < 0.9 and abs(frac - exact) <= 4 * sd, (frac, exact)
    # the spectral abscissa is numpy.roots' per sample (an independent root finder)
    for j in range(0, 20_000, 997):
        r = np.roots([m[j], c[j], k[j] + KP, KI])
        assert res.arrays["spectral_abscissa"][j] == pytest.approx(r.real.max(), abs=1e-9)


def test_grid_and_monte_carlo_agree(msd):
    exact = _exact_fraction()
    n = 40
    g = sw.sweep(msd, grid=n, controller=_given(msd), simulate=False)
    assert g.summary["samples"] == n**3 and g.plan.method == "grid"
    x = g.arrays["params"]
    # every vertex of the box is a grid point; the last parameter varies fastest
    for v in [(0.5, 0.2, 0.8), (2.0, 0.6, 1.2), (0.5, 0.6, 0.8), (2.0, 0.2, 1.2)]:
        assert np.any(np.all(np.isclose(x, v, rtol=0, atol=1e-15), axis=1))
    assert x[0, 2] == 0.8 and x[1, 2] == pytest.approx(0.8 + 0.4 / (n - 1))
    mc = sw.sweep(msd, samples=20_000, seed=3, controller=_given(msd), simulate=False)
    sd = math.sqrt(exact * (1 - exact) / 20_000)
    # a lattice with spacing h = 1/(n - 1) of the box miscounts only the cells the boundary
    # surface cuts: |error| <= 2/(n - 1) is generous for this smooth boundary
    assert abs(g.summary["stable_fraction"] - exact) <= 2 / (n - 1)
    assert abs(mc.summary["stable_fraction"] - exact) <= 4 * sd
    assert abs(g.summary["stable_fraction"] - mc.summary["stable_fraction"]) <= \
        2 / (n - 1) + 4 * sd


@pytest.mark.parametrize("N", [None, 30.0])
def test_worst_cases_reproduce_alone(msd, N):
    """The worst case of each index and spec, simulated alone with numeric.simulate on the
    sweep's grid, gives the reported value (ideal and filtered derivative)."""
    n = 300 if N is None else 150
    ctl = sw.controller_for(msd, N=N)
    res = sw.sweep(msd, samples=n, seed=11, chunk_size=128, n_time=801, controller=ctl)
    s = res.summary
    assert s["stable"] == s["simulated"] == n and res.controller.source == "qrawcp"
    t = np.linspace(0.0, res.simulation["horizon"], 801)
    c = res.controller
    for name in ("ISE", "IAE", "ITAE", "IE", "overshoot", "settling_time"):
        w = s["metrics"][name]["worst"]
        plant = msd.plant_at(w["parameters"])
        r = simulate(plant, PID(c.Kp, c.Ki, c.Kd, N=N), t)
        if name in sw.INDICES:
            alone = performance_indices(t, r.e[0])[name]
        else:
            alone = step_specs(t, r.y[0], unsettled="nan")[name]
        assert alone == pytest.approx(w["value"], rel=1e-9, abs=1e-12), name
        # and it is the worst of the samples
        vals = res.arrays[name][~np.isnan(res.arrays[name])]
        if name == "IE":
            assert np.max(np.abs(vals)) == abs(w["value"])
        else:
            assert np.max(vals) == w["value"]


def test_routh_margin_against_the_symbolic_array():
    """Our vectorised first column against derive.routh's exact array of the same normalised
    polynomial (rational arithmetic), on random polynomials of degrees 2..7."""
    rng = np.random.default_rng(5)
    for deg in range(2, 8):
        C = rng.uniform(0.2, 3.0, size=(6, deg + 1))
        C[:3, rng.integers(0, deg)] *= -1  # some not Hurwitz
        got = sw.routh_margin(C)
        for row, g in zip(C, got, strict=True):
            a = [sympy.Rational(float(v)) for v in row[::-1]]  # highest first
            a = [v / a[0] for v in a]
            w = max(abs(float(v)) ** (1.0 / k) for k, v in enumerate(a) if k > 0)
            w = sympy.Rational(w)
            b = [v / w**k for k, v in enumerate(a)]
            col = routh_array(b, sympy.Symbol("s")).first_column
            want = math.inf
            for e in col:
                if e.has(sympy.Symbol("epsilon")):
                    want = min(want, 0.0)
                    break
                want = min(want, float(e))
                if e <= 0:
                    break
            assert g == pytest.approx(want, rel=1e-9, abs=1e-12), (row, col)


@given(st.lists(st.floats(0.05, 20.0), min_size=3, max_size=7),
       st.floats(0.01, 100.0), st.floats(0.01, 100.0))
def test_routh_margin_sign_and_invariance(c, alpha, beta):
    """margin > 0 iff every root has Re < 0 (numpy.roots, away from the boundary); unchanged
    by scaling the polynomial and by s -> beta s."""
    c = np.asarray(c)
    m = sw.routh_margin(c[None, :])[0]
    r = np.roots(c[::-1])
    sa = r.real.max()
    if abs(sa) > 1e-6 * max(1.0, np.abs(r).max()) and abs(m) > 1e-9:
        assert (m > 0) == (sa < 0)
    scaled = c * alpha * beta ** np.arange(c.size)
    assert sw.routh_margin(scaled[None, :])[0] == pytest.approx(m, rel=1e-9, abs=1e-12)


def test_filtered_characteristic_polynomial(msd):
    """s L0 + N L (from the generated loop polynomial) == den_L + num_L of pid_loop with the
    filter (numpy products), at random points of the box."""
    ctl = sw.controller_for(msd, 2.0, 1.5, 0.7, N=25.0)
    rng = np.random.default_rng(2)
    pts = {"m": rng.uniform(0.5, 2, 9), "c": rng.uniform(0.2, 0.6, 9),
           "k": rng.uniform(0.8, 1.2, 9)}
    ch = sw.characteristic(msd, pts, ctl)
    for j in range(9):
        num, den = msd.plant_at({k: v[j] for k, v in pts.items()})
        Ln, Ld = pid_loop(num, den, 2.0, 1.5, 0.7, N=25.0)
        ref = np.polyadd(Ld, Ln)[::-1]
        np.testing.assert_allclose(ch[j], ref, rtol=1e-12, atol=1e-12)


def test_monte_carlo_chunks_come_from_spawned_seed_sequences(msd):
    p = sw.plan(msd, samples=1000, seed=42, chunk_size=300)
    assert p.n_chunks == 4 and p.chunk_range(3) == (900, 1000)
    kids = np.random.SeedSequence(42).spawn(4)
    for i in range(4):
        a, b = p.chunk_range(i)
        want = np.random.default_rng(kids[i]).uniform(p.lo, p.hi, size=(b - a, 3))
        np.testing.assert_array_equal(p.points(i), want)
    x = np.vstack([p.points(i) for i in range(4)])
    assert np.all((x >= np.array(p.lo)) & (x <= np.array(p.hi)))


def test_bad_input(msd, tmp_path):
    with pytest.raises(InputError, match="not both"):
        sw.plan(msd, samples=10, grid=3)
    for kw in ({"samples": 0}, {"samples": -3}, {"grid": 0}, {"grid": 1}, {"chunk_size": 0},
               {"grid": 10**4}, {"samples": sw.MAX_SAMPLES + 1}):
        with pytest.raises(InputError):
            sw.plan(msd, **kw)
    fixed = tmp_path / "fixed.toml"
    fixed.write_text('[plant]\nnum = "1"\nden = "m*s^2 + s + 1"\n[parameters]\nm = 1.0\n')
    with pytest.raises(InputError, match="no uncertain parameter"):
        sw.plan(load(fixed), samples=10)
    with pytest.raises(InputError, match="--kp and --ki"):
        sw.controller_for(msd, 1.0, None)
    with pytest.raises(InputError, match="positive"):
        sw.controller_for(msd, 1.0, 1.0, N=0.0)


@pytest.mark.parametrize("values", [[0.1] * 5, [0.1, 0.1 + 1e-17, 0.1], [3e-300] * 3,
                                    [1.0, np.inf, 2.0, np.nan]])
def test_statistics_of_degenerate_values(values):
    """Equal or nearly equal values (a metric that does not vary over the box: maglev's IE),
    infinities and NaN: a histogram, percentiles, the worst case, no exception."""
    v = np.asarray(values, dtype=float)
    n = v.size
    arrays = {"params": np.arange(n, dtype=float)[:, None], "stable": np.ones(n, bool),
              "routh_margin": np.ones(n), "spectral_abscissa": v,
              "simulated": np.zeros(n, bool), "settled": np.zeros(n, bool)}
    m = sw.summarise(arrays, ("x",))["metrics"]["spectral_abscissa"]
    fin = v[np.isfinite(v)]
    assert m["count"] == int((~np.isnan(v)).sum()) and m["finite"] == fin.size
    assert sum(m["histogram"]["counts"]) == fin.size
    assert m["histogram"]["edges"][0] <= fin.min() <= fin.max() <= m["histogram"]["edges"][-1]
    assert m["percentiles"]["p50"] == np.percentile(fin, 50)
    assert m["worst"]["value"] == np.nanmax(v)
    assert sw.summarise(arrays, ("x",))["metrics"]["ISE"]["worst"] is None


# --------------------------------------------------------------------------------------------
# local == dask LocalCluster


@pytest.mark.slow
@pytest.mark.xdist_group("dask")
def test_local_equals_local_cluster(msd):
    kw = {"samples": 500, "seed": 9, "chunk_size": 200, "n_time": 201}
    local = sw.sweep(msd, **kw)
    dist = sw.sweep(msd, workers=2, **kw)
    assert dist.execution["mode"] == "LocalCluster" and dist.execution["workers"] == 2
    assert local.plan.n_chunks == 3 and local.summary["simulated"] > 0
    assert local.summary == dist.summary  # every number, bitwise
    assert local.arrays.keys() == dist.arrays.keys()
    for k in local.arrays:
        assert np.array_equal(local.arrays[k], dist.arrays[k], equal_nan=True), k
    a, b = local.to_json(), dist.to_json()
    for d in (a, b):
        d.pop("execution")
        d.pop("timings")
    assert a == b


# --------------------------------------------------------------------------------------------
# the command line


def run(argv, capsys):
    status = cli.main(["sweep", *argv])
    out, err = capsys.readouterr()
    return status, out, err


def test_cli_json_and_figures(tmp_path, capsys):
    out = tmp_path / "out"
    argv = [str(MSD), "--samples", "240", "--seed", "4", "--kp", "1", "--ki", "0.5",
            "--chunk-size", "100", "--json", "--out", str(out)]
    status, text, err = run(argv, capsys)
    assert status == 0, err
    j = json.loads(text)
    assert j["command"] == "sweep" and j["samples"] == 240
    assert j["sampling"] == {**j["sampling"], "method": "monte-carlo", "seed": 4, "chunks": 3}
    assert j["controller"]["source"] == "given" and j["controller"]["Kp"] == 1.0
    assert 0 < j["stable_fraction"] < 1
    assert set(j["metrics"]) == set(sw.METRICS)
    ise = j["metrics"]["ISE"]
    assert ise["percentiles"]["p5"] <= ise["percentiles"]["p50"] <= ise["percentiles"]["p95"]
    assert sum(ise["histogram"]["counts"]) == ise["finite"] == j["simulated"]
    assert set(ise["worst"]["parameters"]) == {"m", "c", "k"}
    names = sorted(p.name for p in out.iterdir())
    assert names == ["sweep-histograms.svg", "sweep-stability.svg", "sweep.json"]
    saved = json.loads((out / "sweep.json").read_text())
    assert saved["metrics"] == j["metrics"]
    first = {n: (out / n).read_bytes() for n in names if n.endswith(".svg")}
    assert all(b.startswith(b"<?xml") and b"Date" not in b for b in first.values())
    status, text2, err = run(argv, capsys)
    assert status == 0, err
    assert {n: (out / n).read_bytes() for n in first} == first  # deterministic SVG
    status, text, err = run([str(MSD), "--grid", "4", "--stability-only"], capsys)
    assert status == 0 and "grid 4^3 = 64 points" in text and "stable fraction 1" in text


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_cli_bad_input_exits_2(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sw, "CONNECT_TIMEOUT", 2.0)
    fixed = tmp_path / "fixed.toml"
    fixed.write_text('[plant]\nnum = "1"\nden = "m*s^2 + s + 1"\n[parameters]\nm = 1.0\n')
    cases = [
        ([str(fixed)], "no uncertain parameter"),
        ([str(MSD), "--samples", "0"], "must be positive"),
        ([str(MSD), "--grid", "-2"], "must be positive"),
        ([str(MSD), "--samples", "5", "--grid", "3"], "not allowed with argument"),
        ([str(MSD), "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"],
         "not allowed with argument"),
        ([str(MSD), "--workers", "0"], "must be positive"),
        ([str(MSD), "--kp", "1"], "--kp and --ki"),
        ([str(MSD), "--samples", "x"], "invalid int value"),
        ([str(tmp_path / "missing.toml")], "file not found"),
        ([str(MSD), "--samples", "10", "--scheduler", f"tcp://127.0.0.1:{_free_port()}"],
         "cannot reach the dask scheduler"),
    ]
    for argv, msg in cases:
        status, out, err = run(argv, capsys)
        assert status == 2, (argv, err)
        assert out == "" and err.startswith("pidkit: error: ") and msg in err, (argv, err)
        assert err.count("\n") == 1, err
