"""``pidkit routh`` through the dispatcher (reports.cli.main) and once as a subprocess."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy

from reports import cli
from reports.commands.routh import MAX_CLI_DEGREE, MAX_CLI_PARAM_DEGREE

REPO = Path(__file__).resolve().parents[1]
K = sympy.Symbol("K")

KEYS = {"stable_intervals", "critical_values", "first_column", "rows", "events"}


def run(argv, capsys):
    status = cli.main(["routh", *argv])
    out, err = capsys.readouterr()
    return status, out, err


def test_k_family_json(capsys):
    status, out, err = run(["s^3 + 3*s^2 + 2*s + K", "--param", "K", "--json"], capsys)
    assert status == 0 and err == ""
    j = json.loads(out)
    assert KEYS <= set(j)
    assert j["stable_intervals"] == [[0.0, 6.0]]
    assert j["stable_intervals_exact"] == [["0", "6"]]
    assert j["critical_values"] == [6.0] and j["critical_values_exact"] == ["6"]
    assert j["events"] == [] and j["param"] == "K" and j["degree"] == 3
    assert j["root_counts"] is None and j["lowest_terms"] is True  # counts need numbers
    expected = [1, 3, 2 - K / 3, K]
    assert len(j["first_column"]) == 4
    for text, want in zip(j["first_column"], expected, strict=True):
        assert sympy.simplify(sympy.sympify(text, locals={"K": K}) - want) == 0
    assert set(j["rows"]) == {"s^3", "s^2", "s^1", "s^0"}
    assert j["rows"]["s^3"] == ["1", "2"] and j["rows"]["s^2"] == ["3", "K"]
    # numeric cross-check of the answer: Hurwitz inside, not outside
    for k, stable in ((0.1, True), (5.9, True), (-0.1, False), (6.1, False)):
        assert bool(np.max(np.roots([1, 3, 2, k]).real) < 0) is stable


def test_text_output(capsys):
    status, out, err = run(["s^4 + 2*s^3 + 3*s^2 + 2*s + K", "--param", "K"], capsys)
    assert status == 0 and err == ""
    assert "Hurwitz for: 0 < K < 2" in out and "critical values (s^1 row = 0): 2" in out
    assert "s^4 |" in out


def test_infinite_end_is_null(capsys):
    status, out, _ = run(["K*s^2 + s + 1", "--param", "K", "--json"], capsys)
    j = json.loads(out)
    assert status == 0 and j["stable_intervals"] == [[0.0, None]] and j["degree_drop"] == [0.0]
    status, out, _ = run(["K*s^2 + s + 1", "--param", "K"], capsys)
    assert "0 < K < inf" in out


def test_irrational_ends(capsys):
    status, out, _ = run(["s^3 + K*s^2 + (1+K)*s + 2 - K", "--param", "K", "--json"], capsys)
    j = json.loads(out)
    assert status == 0
    assert j["stable_intervals"] == [[pytest.approx(3**0.5 - 1, rel=1e-15), 2.0]]
    lo = sympy.sympify(j["stable_intervals_exact"][0][0])
    assert sympy.simplify(lo - (sympy.sqrt(3) - 1)) == 0


def test_special_rules_reported(capsys):
    status, out, _ = run(["s^5 + 2*s^4 + 2*s^3 + 4*s^2 + 11*s + 10 + 0*K", "--param", "K",
                          "--json"], capsys)
    j = json.loads(out)
    assert status == 0
    assert j["events"] == [{"rule": "epsilon", "power": 3}]
    assert j["stable_intervals"] == []
    assert "epsilon" in j["first_column"][2]
    rc = j["root_counts"]  # no K left: exact counts (the epsilon method is valid here)
    assert (rc["rhp"], rc["lhp"], rc["imaginary_axis"]) == (2, 3, 0)
    assert rc["common_factor"] == "1" and rc["array_sign_changes"] == 2
    assert rc["rules"] == [{"rule": "epsilon", "row": "s^3", "table": "reduced"}]
    status, out, _ = run(["(s^2 + 1)*(s + K)", "--param", "K"], capsys)
    assert status == 0
    assert "auxiliary polynomial" in out and "Hurwitz for no value of K" in out


def test_other_parameter_names(capsys):
    status, out, _ = run(["(Mc + 1)*s^2 + 2*s + 3 - Mc", "--param", "Mc", "--json"], capsys)
    j = json.loads(out)
    assert status == 0 and j["param"] == "Mc"
    assert j["stable_intervals"] == [[-1.0, 3.0]]


def test_leading_minus_and_polynomial_text(capsys):
    status, out, _ = run(["-s^2 - s - K", "--param", "K", "--json"], capsys)
    j = json.loads(out)
    assert status == 0 and j["stable_intervals"] == [[0.0, None]]
    assert j["polynomial"] == "-s**2 - s - K"
    s = sympy.Symbol("s")
    back = sympy.sympify(j["polynomial"], locals={"K": K, "s": s})
    assert sympy.expand(back - (-(s**2) - s - K)) == 0


@pytest.mark.parametrize(
    "argv, message",
    [
        (["s^2 + K*", "--param", "K"], "unexpected end"),
        (["s^2 + T*s + K", "--param", "K"], "unknown name 'T'"),
        (["s^2 + K", "--param", "2K"], "simple identifier"),
        (["s^2 + K", "--param", "K;rm"], "simple identifier"),
        (["s^2 + s", "--param", "s"], "differ"),
        (["K^2 + 3*K", "--param", "K"], "constant in s"),
        (["s^2 + a*s + b", "--param", "a"], "unknown name 'b'"),
        (["exp(s)", "--param", "K"], "unknown name 'exp'"),
        (["s^2 + K", "--param", "pi"], "reserved"),
        ([f"s^{MAX_CLI_DEGREE + 1} + K", "--param", "K"], "at most"),
        ([f"s + K^{MAX_CLI_PARAM_DEGREE + 1}", "--param", "K"], "at most"),
        (["s^2 + K"], "--param"),
    ],
)
def test_errors_are_one_line_exit_2(argv, message, capsys):
    status, out, err = run(argv, capsys)
    assert status == 2 and out == ""
    assert err.startswith("pidkit: error: ") and err.count("\n") == 1
    assert message in err, err


def test_subprocess():
    ok = subprocess.run(
        [sys.executable, "-m", "reports.cli", "routh", "s^3 + 3*s^2 + 2*s + K", "--param", "K",
         "--json"],
        capture_output=True, text=True, cwd=REPO, timeout=120,
    )
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["stable_intervals"] == [[0.0, 6.0]]
    bad = subprocess.run(
        [sys.executable, "-m", "reports.cli", "routh", "s^3 + __import__", "--param", "K"],
        capture_output=True, text=True, cwd=REPO, timeout=120,
    )
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.startswith("pidkit: error:") and bad.stderr.count("\n") == 1
