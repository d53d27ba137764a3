"""Extreme but legal numbers (issue 10, item 6): every command either succeeds with strict JSON
(no ``NaN``/``Infinity``) or fails with exit 2 and ONE line on stderr, never exit 1 or a
numpy/scipy warning.  The cases are the fuzz run's findings plus ones built the same way; the
handling lives in one place (:mod:`reports.cli`'s ``numeric_guard`` and
:mod:`reports.strict_json`), so these tests also pin that no command bypasses it."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from derive.errors import InputError, NumericalError
from reports.cli import main, numeric_guard
from reports.strict_json import dumps, strict

CIPS = ["cips", "mass-bound", "--gains", "6.9964,0.2,5,50.3294,5,10"]
LQG = ["lqg", "--num", "3", "--den", "1 2 5 1", "--q", "1,2,3", "--r", "0.5", "--w", "2"]

CASES = [
    ["routh", "s^3 + K*s^2 + 1e40*s + K^2+1", "--param", "K"],
    CIPS + ["--set", "g=1e300"],
    CIPS + ["--set", "g=1e-300"],
    ["sbl", "--num", "1", "--den", "(s+1)^4", "--kd", "0", "--wmax=1e-320"],
    ["sbl", "--num", "1", "--den", "(s+1)^4", "--kd", "0", "--wmax=1e300"],
    LQG + ["--v=1e-320"],
    LQG + ["--v=1e-300"],
    LQG + ["--v=1e300"],
    ["rips", "model", "--set", "Mp=1e300,Lp=1e300"],
    ["rips", "model", "--set", "Mp=1e-300"],
    ["lfc", "design", "--model", "nonreheat", "--r=1e308"],
    ["lfc", "design", "--model", "nonreheat", "--r=1e-308"],
    ["qrawcp", "--num", "1", "--den", "1 2 1", "--kd=1e308"],
    ["qrawcp", "--num", "1e300", "--den", "1 2 1", "--kd=1"],
    ["qrawcp", "--num", "1", "--den", "1 1e300 1", "--lam-rule", "value:-1"],
    ["qrawcp", "--num", "1", "--den", "1 2 1", "--kd", "1", "--q", "1e308,1e308"],
    ["kharitonov", "--lower", "1e-300,2,3,1", "--upper", "1e300,3,4,1"],
]


def _run(capsys, argv):
    status = main(argv + ["--json"])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.mark.parametrize("argv", CASES, ids=lambda a: " ".join(a)[:60])
def test_extreme_numbers_give_strict_json_or_one_line(capsys, argv):
    status, out, err = _run(capsys, argv)
    assert status in (0, 2), (status, err)
    if status == 0:
        assert err == ""
        for bad in ("NaN", "Infinity"):
            assert bad not in out
        json.loads(out)  # strict JSON: Python's parser accepts NaN, so check the text as well
    else:
        assert out == ""
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("pidkit: error: "), err


@pytest.mark.parametrize("rule", ["value:١", "value:1_0", "dominant:1_5", "value:nan",
                                  "value:inf", "value:0x10"])
def test_rule_numbers_use_the_project_parser(capsys, rule):
    """Python's ``float`` accepts Arabic-Indic digits and ``1_0``: the rule's number must not."""
    status, out, err = _run(capsys, ["qrawcp", "--num", "1", "--den", "1 2 1", "--lam-rule", rule])
    assert status == 2 and out == "" and err.startswith("pidkit: error: ")
    status, out, err = _run(capsys, ["lfc", "design", "--model", "nonreheat", "--rule", rule])
    assert status == 2 and out == "" and err.startswith("pidkit: error: ")


@pytest.mark.parametrize("tol", ["-1", "0", "-1e-9"])
def test_infer_weights_tol_must_be_positive(capsys, tol):
    status, out, err = _run(capsys, ["infer-weights", "--num", "2", "--den", "1 3 2 0",
                                     "--gains", "5,1,2", "--lam-rule", "kn", "--tol", tol])
    assert status == 2 and "tol must be positive" in err


def test_lqg_blames_a_numerically_singular_v(capsys):
    for v in ("1e-300", "1e-320"):
        status, _, err = _run(capsys, LQG + ["--v", v])
        assert status == 2 and "V is numerically singular" in err, err


def test_lqr_refuses_a_riccati_solution_that_does_not_solve_it():
    """scipy returns P = 0 for R = 1e-16 against Q = 2 e3 e3^T (the filter Riccati equation of
    ``pidkit lqg --v 1e-16``): K = 0 would be a wrong answer."""
    from numeric.lqr import lqr

    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, -5.0, -2.0]]).T
    B = np.array([[3.0], [0.0], [0.0]])
    Q = np.zeros((3, 3))
    Q[2, 2] = 2.0
    with pytest.raises(NumericalError, match="not solved accurately"):
        lqr(A, B, Q, np.array([[1e-16]]))
    res = lqr(A, B, Q, np.array([[1e-8]]))  # ill-scaled but solvable
    P, K = res.P, res.K
    r = A.T @ P + P @ A - P @ B @ K + Q
    assert np.linalg.norm(r) <= 1e-8 * np.linalg.norm(P @ B @ K)
    assert np.max(np.linalg.eigvals(A - B @ K).real) < 0


def test_strict_json_writes_infinities_as_strings_and_refuses_nan():
    assert strict({"a": [1.0, math.inf, -math.inf], "b": np.float64(2.5)}) == {
        "a": [1.0, "inf", "-inf"], "b": 2.5}
    assert json.loads(dumps({"x": np.array([1.0, np.inf])})) == {"x": [1.0, "inf"]}
    with pytest.raises(NumericalError, match=r"NaN\) at design\.Kp"):
        strict({"design": {"Kp": math.nan}})
    assert issubclass(NumericalError, InputError)  # exit 2 like every input error


def test_numeric_guard_turns_overflow_and_warnings_into_one_error():
    with pytest.raises(NumericalError, match="numerical failure"):
        with numeric_guard():
            np.array([1e308]) * 10.0
    with pytest.raises(NumericalError, match="numerical failure"):
        with numeric_guard():
            import warnings

            warnings.warn("ill-conditioned matrix", RuntimeWarning, stacklevel=1)
    with numeric_guard():  # division by zero keeps its IEEE meaning (a margin may be inf)
        assert np.array([1.0]) / 0.0 == np.inf
    with numeric_guard(active=False), np.errstate(over="ignore"):  # pidkit build: studies
        assert np.isinf(np.array([1e308]) * 10.0)[0]  # record divergence as data
