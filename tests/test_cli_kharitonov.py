"""``pidkit kharitonov`` through the dispatcher (reports.cli.main) and once as a subprocess."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from reports import cli

REPO = Path(__file__).resolve().parents[1]


def run(argv, capsys):
    status = cli.main(["kharitonov", *argv])
    out, err = capsys.readouterr()
    return status, out, err


def test_json_degree3(capsys):
    # s^3 + [2, 3] s^2 + [3, 4] s + [1, 5]: l1 l2 - u0 u3 = 3*2 - 5 = 1 > 0 -> robustly stable
    status, out, err = run(["--lower", "1,3,2,1", "--upper", "5,4,3,1", "--json"], capsys)
    assert status == 0 and err == ""
    j = json.loads(out)
    assert j["names"] == ["K1", "K2", "K3", "K4"]
    assert j["polynomials"] == [[1, 3, 3, 1], [1, 4, 3, 1], [5, 3, 2, 1], [5, 4, 2, 1]]
    assert j["robustly_stable"] is True and j["hurwitz"] == [True] * 4
    assert j["test_set"]["polynomials"] == ["K3"] and j["test_set"]["verdict"] is True
    assert "Theorem 6.1" in j["test_set"]["rule"]
    assert j["order"] == "coefficients constant term first"
    for poly, rts in zip(j["polynomials"], j["roots"], strict=True):
        assert len(rts) == 3 and all(len(r) == 2 for r in rts)
        z = np.array([complex(*r) for r in rts])
        # roots are roots: |p(z)| small relative to the coefficient scale (tolerance 1e-9)
        assert np.all(np.abs(np.polyval(poly[::-1], z)) < 1e-9 * max(np.abs(poly)) * 10)
        assert np.all(z.real < 0)
    # K1 = (s + 1)^3: a triple root at -1 (numpy's root finder spreads it by ~1e-5)
    np.testing.assert_allclose([r[0] for r in j["roots"][0]], [-1, -1, -1], atol=1e-4)


def test_not_robust_and_negative_numbers(capsys):
    status, out, _ = run(["--lower", "1,3,2,1", "--upper", "7,4,3,1", "--json"], capsys)
    assert status == 0  # a verdict, not an error
    j = json.loads(out)
    assert j["robustly_stable"] is False and j["hurwitz"][2] is False
    assert j["max_real_part"][2] > 0
    status, out, _ = run(["--lower", "-2,-3", "--upper", "-1,-1", "--json"], capsys)
    j = json.loads(out)
    assert status == 0 and j["robustly_stable"] is True and j["test_set"]["polynomials"] == []
    status, out, _ = run(["--lower", "-1,2,1", "--upper", "1,3,2", "--json"], capsys)
    assert status == 0 and json.loads(out)["robustly_stable"] is False


def test_constant_term_reaching_zero_is_a_verdict_not_a_crash(capsys):
    """Issue 10, item 4: K3 (the degree-3 test set) is Hurwitz here, K1 = -1 + 2s + 4s^2 + s^3
    is not; the box contains members with a_0 <= 0, so it is not robustly stable."""
    status, out, err = run(["--lower=-1,2,3,1", "--upper=2,3,4,1", "--json"], capsys)
    assert status == 0 and err == ""
    j = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-strict JSON {c}"))
    assert j["robustly_stable"] is False and j["hurwitz"] == [False, False, True, True]
    assert j["reason"] == "the box contains polynomials with a_0 <= 0: not robustly stable"
    ts = j["test_set"]
    assert ts["verdict"] is False and ts["polynomials"] == []
    assert ts["sign_condition"]["holds"] is False and ts["sign_condition"]["violations"] == [0]
    assert j["witness"] == {"name": "K1", "coefficients": [-1, 2, 4, 1]}
    status, out, err = run(["--lower=-1,2,3,1", "--upper=2,3,4,1"], capsys)
    assert status == 0 and err == ""
    assert "robustly stable: NO (the box contains polynomials with a_0 <= 0" in out
    assert "witness (a member of the box, not Hurwitz): K1 = -1 +2*s +4*s^2 +1*s^3" in out


def test_negative_leading_family_is_the_mirrored_one(capsys):
    status, out, _ = run(["--lower=-2,-3,-4,-1", "--upper=1,-2,-3,-1", "--json"], capsys)
    neg = json.loads(out)
    status2, out, _ = run(["--lower=-1,2,3,1", "--upper=2,3,4,1", "--json"], capsys)
    pos = json.loads(out)
    assert status == status2 == 0
    assert neg["robustly_stable"] is pos["robustly_stable"] is False
    assert neg["test_set"]["sign_condition"]["violations"] == [0]
    assert "a_0 >= 0 although the leading coefficient is negative" in neg["reason"]


def test_space_separated_and_high_degree(capsys):
    lo = np.poly(-np.arange(1, 9))[::-1]  # (s+1)...(s+8), constant first
    status, out, _ = run(["--lower", " ".join(f"{v:g}" for v in lo * 0.99),
                          "--upper", " ".join(f"{v:g}" for v in lo * 1.01), "--json"], capsys)
    assert status == 0
    j = json.loads(out)
    assert len(j["polynomials"][0]) == 9 and j["test_set"]["polynomials"] == list(j["names"])
    assert j["robustly_stable"] is True


def test_text_output(capsys):
    status, out, _ = run(["--lower", "1,3,2,1", "--upper", "5,4,3,1"], capsys)
    assert status == 0
    assert "K3 [u l l u]" in out and "robustly stable: yes" in out and "reduced test set: K3" in out
    status, out, _ = run(["--lower", "1,3,2,1", "--upper", "7,4,3,1"], capsys)
    assert "robustly stable: NO" in out and "Hurwitz: NO" in out


@pytest.mark.parametrize("argv, message", [
    (["--lower", "1,2", "--upper", "1,2,3"], "different lengths (2 and 3 coefficients)"),
    (["--lower", "3,1", "--upper", "2,1"],
     "empty interval for the s^0 coefficient: lower 3 > upper 2"),
    (["--lower", "1,2,-1", "--upper", "2,3,1"], "leading (s^2) coefficient interval [-1, 1]"),
    (["--lower=-1,2,3,-1", "--upper=2,3,4,1"], "needs a leading coefficient of fixed sign"),
    (["--lower", "1,2,0", "--upper", "2,3,0"], "contains 0"),
    (["--lower", "1,abc", "--upper", "2,3"], "not a number"),
    (["--lower", "1,inf", "--upper", "2,3"], ""),
    (["--lower", "1,1e400", "--upper", "2,3"], "overflows"),
    (["--lower", ",".join(["1"] * 52), "--upper", ",".join(["2"] * 52)],
     "--lower has 52 coefficients: at most 51"),
    (["--lower", "1", "--upper", "2"], "at least 2 coefficients"),
    (["--lower", "", "--upper", "2,3"], ""),
    (["--upper", "2,3"], "--lower"),
])
def test_errors_are_one_line_exit_2(argv, message, capsys):
    status, out, err = run(argv, capsys)
    assert status == 2 and out == ""
    assert err.startswith("pidkit: error: ") and err.count("\n") == 1
    assert message in err


def test_subprocess():
    ok = subprocess.run(
        [sys.executable, "-m", "reports.cli", "kharitonov", "--lower", "1,3,2,1",
         "--upper", "5,4,3,1", "--json"],
        capture_output=True, text=True, cwd=REPO, timeout=120,
    )
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["robustly_stable"] is True
    bad = subprocess.run(
        [sys.executable, "-m", "reports.cli", "kharitonov", "--lower", "3,1", "--upper", "2,1"],
        capture_output=True, text=True, cwd=REPO, timeout=120,
    )
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.count("\n") == 1 and "empty interval" in bad.stderr
