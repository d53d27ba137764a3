"""Benchmarks of the Section 5.6 GUI's simulations (pytest-benchmark; no timed assertions).

The issue asks for a 10 s nonlinear CIPS run "in well under a second".  Measured: a click on
Run through :class:`gui.model.GuiModel` (design + simulation + messages) for the LQR and the
two-loop PID, and the simulation alone (:func:`numeric.pendulum_loop.simulate`).

Run: ``make bench`` or ``pytest benchmarks/bench_gui.py -o python_files='bench_*.py'
--benchmark-only``.
"""

from __future__ import annotations

import numpy as np
import pytest

from gui.model import GuiModel
from numeric import pendulum_loop as pl

LQR_PID = (43.3, 33.796, 2.254, 120.9, 247.43, 10.0)  # (5.17)
T10 = np.linspace(0.0, 10.0, 1001)


@pytest.fixture(scope="module")
def model():
    m = GuiModel()
    m.load_demo()
    m.saturation = False
    m.run()  # warm: generated code, lambdified models
    return m


def test_bench_gui_run_lqr_nonlinear_10s(benchmark, model):
    """Run on the demo: LQR design + 10 s nonlinear CIPS (10 ms grid) through the model."""
    model.controller, model.model = "LQR", "nonlinear"
    run = benchmark(model.run)
    assert run.t[-1] == 10.0


def test_bench_gui_run_pid_nonlinear_10s(benchmark, model):
    """Run with the LQR-PID [1] (N = 100): PID check, the cart-mass range (Routh, SymPy) and
    the 10 s nonlinear run."""
    model.controller, model.model = "PID", "nonlinear"
    model.preset_lqr_pid()
    run = benchmark(model.run)
    assert run.t[-1] == 10.0


@pytest.mark.parametrize("N", [None, 100.0], ids=["ideal-D", "N=100"])
def test_bench_simulate_two_loop_pid_nonlinear_10s(benchmark, N):
    """The simulation alone: the two-loop PID on the nonlinear CIPS, 10 s, 10 ms grid (RK4
    step from the closed loop's spectral radius: 1 substep ideal, 3 with the filter)."""
    plant = pl.cips_plant()
    ctrl = pl.cips_two_loop_pid(LQR_PID, N)
    res = benchmark(pl.simulate, plant, ctrl, T10, [0, 0, 0.1, 0], model="nonlinear",
                    u_limit=20.0 / 15.0)
    assert res.t.size == 1001
