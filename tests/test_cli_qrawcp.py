"""``pidkit qrawcp`` through the dispatcher (reports.cli.main) and once as a subprocess."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from reports import cli

REPO = Path(__file__).resolve().parents[1]


def run(argv, capsys):
    status = cli.main(["qrawcp", *argv])
    out, err = capsys.readouterr()
    return status, out, err


def test_example1_json(capsys):
    status, out, err = run(["--num", "1", "--den", "1 2 1", "--kd", "10", "--json"], capsys)
    assert status == 0 and err == ""
    j = json.loads(out)
    assert j["Kd"] == 10.0
    assert j["lam"] == pytest.approx(-9.585786, rel=1e-6)
    assert j["Kp"] == pytest.approx(23.556349, rel=1e-6)
    assert j["Ki"] == pytest.approx(13.556349, rel=1e-6)
    assert j["lqr_gain"] == pytest.approx([0.414214, 0.414214], rel=1e-5)
    assert j["matched"] == [0, 1, 2] and j["residual"] == {} and j["stable"] is True
    assert j["rule"] == "kd" and j["q"] == [1.0, 1.0] and j["r"] == 1.0
    assert len(j["closed_loop_poles"]) == 3 and len(j["achieved_poly"]) == 4
    assert "L" in j["formulas"] and "Kp" in j["formulas"]


def test_text_output(capsys):
    status, out, _ = run(["--num", "1", "--den", "(s+1)^4"], capsys)  # default rule auto
    assert status == 0
    assert "Kp = 1.37803" in out and "rule auto: s3 mirrored" in out and "stable: yes" in out
    assert "why this rule: the exact s^3 match" in out and "s^4" in out
    assert "--lam-rule value:-0.19528509070769703" in out
    status, out, _ = run(["--num", "1", "--den", "(s+1)^4", "--lam-rule", "s3"], capsys)
    assert status == 0 and "rule s3," in out and "stable: NO" in out and "why" not in out


def test_expression_plant_and_rules(capsys):
    status, out, _ = run(["--num", "1.362e8", "--den", "s^2 + 1000*s + 8.476e4",
                          "--lam-rule", "dominant:2", "--json"], capsys)
    assert status == 0
    j = json.loads(out)
    assert j["lam"] == pytest.approx(-187.0054, rel=1e-6)
    assert j["Ki"] == pytest.approx(0.11638, rel=1e-4)
    status, out, _ = run(["--num", "1", "--den", "1 4 6 4 1", "--lam-rule", "coefficient",
                          "--delta", "-2", "--q", "1,2,3,4", "--r", "0.5", "--json"], capsys)
    assert status == 0
    j = json.loads(out)
    assert j["q"] == [1.0, 2.0, 3.0, 4.0] and j["r"] == 0.5 and j["matched"] == [0, 1, 2]
    status, out, _ = run(["--num", "1", "--den", "1 4 6 4 1", "--pi", "--json"], capsys)
    assert status == 0 and json.loads(out)["Kd"] == 0.0


@pytest.mark.parametrize("den", ["(s+1)^5", "(s+1)*(s+2)*(s+3)*(s+4)*(s+5)*(s+6)*(s+7)"])
def test_orders_the_thesis_never_used(den, capsys):
    status, out, _ = run(["--num", "2", "--den", den, "--lam-rule", "value:-3", "--json"],
                         capsys)
    assert status == 0
    j = json.loads(out)
    n = len(j["lqr_gain"])
    assert n in (5, 7) and len(j["achieved_poly"]) == n + 2 and j["lam"] == -3.0
    assert set(j["residual"]) == {f"s^{k}" for k in range(3, n + 1)}


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--q", "-1,1"], "positive semi-definite"),
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--r", "0"], "R must be positive"),
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--r", "-1e-3"], "R must be positive"),
        (["--num", "s^3", "--den", "1 2 1", "--kd", "1"], "improper"),
        (["--num", "s", "--den", "1 2 1", "--kd", "1"], "zero at s = 0"),
        (["--num", "s^2+1", "--den", "1 2 1"], "biproper"),
        (["--num", "0", "--den", "1 2 1", "--kd", "1"], "zero gain"),
        (["--num", "1", "--den", "1 4 6 4 1", "--q", "1,1,1"],
         "--q has 3 entries but the plant has order 4"),
        (["--num", "1", "--den", "1 2 1", "--lam-rule", "fastest"], "unknown lambda rule"),
        (["--num", "1", "--den", "1 2 1", "--lam-rule", "dominant:-1"], "M > 0"),
        (["--num", "1", "--den", "1 2 x", "--kd", "1"], "unknown name"),
        (["--num", "1", "--den", "1 2 (", "--kd", "1"], ""),
        (["--num", "1", "--den", "1 2 1", "--lam-rule", "kd"], "needs a derivative gain"),
        (["--num", "1", "--den", "1 2 1", "--delta", "1"], "--delta applies only"),
        (["--num", "1", "--den", "1 2 1", "--lam-rule", "s3", "--delta", "1"],
         "--delta applies only"),
        (["--num", "1", "--den", "1 4 6 4 1", "--kd", "1"], "2nd-order"),
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--lam-rule", "s3"], "not allowed"),
        (["--den", "1 2 1", "--kd", "1"], "--num"),
    ],
)
def test_errors_are_one_line_exit_2(argv, message, capsys):
    status, out, err = run(argv, capsys)
    assert status == 2 and out == ""
    assert err.startswith("pidkit: error: ") and err.count("\n") == 1
    assert message in err


def test_subprocess(tmp_path):
    env = dict(os.environ, PIDKIT_GEN_DIR=str(tmp_path / "gen"))
    ok = subprocess.run(
        [sys.executable, "-m", "reports.cli", "qrawcp", "--num", "1", "--den", "1 2 1",
         "--kd", "10", "--json"],
        capture_output=True, text=True, cwd=REPO, env=env, timeout=120,
    )
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["Kp"] == pytest.approx(23.556349, rel=1e-6)
    assert list((tmp_path / "gen").glob("qrawcp_n2_kd-*.py"))
    bad = subprocess.run(
        [sys.executable, "-m", "reports.cli", "qrawcp", "--num", "1", "--den", "1 2 1",
         "--q", "-1,1", "--kd", "1"],
        capture_output=True, text=True, cwd=REPO, env=env, timeout=120,
    )
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.count("\n") == 1 and "positive semi-definite" in bad.stderr


OLD_KEYS = {"Kp", "Ki", "Kd", "lam", "lqr_gain", "lqr_poles", "target_poly", "achieved_poly",
            "matched", "residual", "closed_loop_poles", "stable", "rule", "q", "r", "formulas"}


def test_issue_plant_default_rule_is_stable(capsys):
    """Issue 12: ``pidkit qrawcp --num 2 --den "1 12 20.02 0"`` (no rule) gave an unstable
    loop; the default is now the thesis's reading and says so."""
    status, out, err = run(["--num", "2", "--den", "1 12 20.02 0", "--json"], capsys)
    assert status == 0 and err == ""
    j = json.loads(out)
    assert OLD_KEYS <= set(j) and {"rule_reason", "explicit_rule", "residual_norm"} <= set(j)
    assert j["stable"] is True and j["rule"] == "auto: s3 mirrored"
    assert "right half-plane" in j["rule_reason"] and j["lam"] < 0
    assert all(re < 0 for re, _ in j["closed_loop_poles"])
    status, out, _ = run(["--num", "2", "--den", "1 12 20.02 0", "--lam-rule", "auto"], capsys)
    assert status == 0 and "rule auto: s3 mirrored" in out and "why this rule" in out


def test_plant_with_zeros_and_no_stabilising_pole(capsys):
    status, out, _ = run(["--num", "s+3", "--den", "(s+1)^2*(s+2)", "--lam-rule", "value:-2",
                          "--json"], capsys)
    assert status == 0
    j = json.loads(out)
    assert j["matched"] == [0, 1, 2] and set(j["residual"]) == {"s^3"} and j["num"] == [1.0, 3.0]
    status, out, _ = run(["--num", "1", "--den", "s^3 - 1"], capsys)
    assert status == 0 and "stable: NO" in out
    assert "no added-pole location stabilises this plant with QRAWCP" in out
