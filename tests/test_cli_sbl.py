"""``pidkit sbl`` through the dispatcher (reports.cli.main) and once as a subprocess.

- Example 3 (1/(s+1)^4, Kd = 0): one region of area 10/3 (rel 1e-9), the locus closes at w = 1,
  the boundary is the corrected (2.30)-(2.31) and has at most 2000 samples; stabilising Kp
  exactly (-1, 4), a bounded region;
- --point agrees with an independent closed-loop root count (SymPy polynomial, numpy roots);
  point_in_region is the exact test: the issue's PI points (5, 10), (5, 103) on 1/(s^2+8s+8) are
  in the region and in the drawing (they were outside a 241-point raster);
- 1/(s^2 + 0.4 s + 4): stabilising Kp (-4, inf) in the JSON and the text (a grid gave -2);
- a plant with zeros the thesis never used ((s - 1)/(s + 1)^3, negative Kd), expressions;
- --kp-range/--ki-range/--resolution set the box and the grid; bad values are one-line exit-2
  errors, like --wmax=1e-320 (the fuzzed case: it was an internal error, exit 1);
- extreme but legal numbers: exit 0 with strict JSON (no NaN/Infinity) or exit 2 with one line;
- no stable region: empty list and a note, exit 0; one-line exit-2 errors for bad input.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from derive import sbl as dsbl
from reports import cli

REPO = Path(__file__).resolve().parents[1]


def run(argv, capsys):
    status = cli.main(["sbl", *argv])
    out, err = capsys.readouterr()
    return status, out, err


def rhp_sympy(num, den, kd, kp, ki) -> int:
    delta = dsbl.characteristic(num, den).subs({dsbl.Kp: sp.nsimplify(kp),
                                                dsbl.Ki: sp.nsimplify(ki),
                                                dsbl.Kd: sp.nsimplify(kd)})
    c = [float(x) for x in sp.Poly(delta, dsbl.s).all_coeffs()]
    return int(np.sum(np.roots(c).real >= 0))


def test_example3_json(capsys):
    status, out, err = run(["--num", "1", "--den", "(s+1)^4", "--kd", "0", "--point", "0.35,0.3",
                            "--json"], capsys)
    assert status == 0 and err == ""
    j = json.loads(out)
    assert j["kd"] == 0.0 and j["wmax"] == pytest.approx(1.0) and j["w_close"] == pytest.approx(1.0)
    assert j["plant"] == {"num": [1.0], "den": [1.0, 4.0, 6.0, 4.0, 1.0]}
    b = j["boundary"]
    assert set(b) == {"w", "Kp", "Ki"} and 2 <= len(b["w"]) <= 2000
    assert len(b["Kp"]) == len(b["Ki"]) == len(b["w"])
    w = np.array(b["w"])
    np.testing.assert_allclose(b["Kp"], -(w**4) + 6 * w**2 - 1, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b["Ki"], 4 * w**2 * (1 - w**2), rtol=1e-9, atol=1e-12)
    assert len(j["stable_regions"]) == 1 and j["clipped"] == [False]
    assert j["areas"][0] == pytest.approx(10.0 / 3.0, rel=1e-9)
    ring = np.array(j["stable_regions"][0])
    assert ring.shape[1] == 2 and np.allclose(ring[0], ring[-1])
    assert ring[:, 1].min() >= -1e-9 and ring[:, 1].max() <= 1.0 + 1e-6  # Ki in [0, 1]
    assert "Ki = 0" in j["ki_zero_line"] and "note" not in j
    assert j["stabilising_kp"] == [[-1.0, pytest.approx(4.0, rel=1e-12)]] and j["bounded"]
    assert j["tolerance"]["kp"] == pytest.approx(6.0 / (4 * 241))
    assert j["point"] == [0.35, 0.3] and j["point_stable"] is True and j["rhp_roots"] == 0
    assert j["point_in_region"] is True and len(j["closed_loop_roots"]) == 5


@pytest.mark.parametrize("point", ["0.35,1.1", "4.5,0.1", "0.35,-0.05", "-0.9,0.01", "3,0.5"])
def test_point_agrees_with_closed_loop_roots(point, capsys):
    status, out, _ = run(["--num", "1", "--den", "1 4 6 4 1", "--kd", "0", "--point", point,
                          "--json"], capsys)
    assert status == 0
    j = json.loads(out)
    kp, ki = (float(v) for v in point.split(","))
    expected = rhp_sympy([1], [1, 4, 6, 4, 1], 0, kp, ki)
    assert j["rhp_roots"] == expected and j["point_stable"] is (expected == 0)


@pytest.mark.parametrize("point", ["5,10", "5,103"])
def test_issue_points_are_in_the_region(point, capsys):
    status, out, err = run(["--num", "1", "--den", "s^2 + 8*s + 8", "--kd", "0", "--point", point,
                            "--json"], capsys)
    assert status == 0 and err == ""
    j = json.loads(out)
    kp, ki = (float(v) for v in point.split(","))
    assert rhp_sympy([1], [1, 8, 8], 0, kp, ki) == 0 and 0 < ki < 8 * (8 + kp)
    assert j["point_stable"] is True and j["rhp_roots"] == 0
    assert j["point_in_region"] is True and j["point_in_drawing"] is True
    assert j["stabilising_kp"] == [[-8.0, None]] and j["bounded"] is False
    assert j["bbox"]["ki"][0] < ki < j["bbox"]["ki"][1] < 2000.0
    assert "unbounded" in j["note"]


def test_point_on_the_boundary_is_not_stabilising(capsys):
    status, out, _ = run(["--num", "1", "--den", "1 8 8", "--kd", "0", "--point", "5,104",
                          "--json"], capsys)
    j = json.loads(out)
    assert status == 0 and j["point_stable"] is False and j["point_in_region"] is False
    assert j["rhp_roots"] == 2  # the pair on the imaginary axis


def test_true_kp_range(capsys):
    status, out, _ = run(["--num", "1", "--den", "s^2 + 0.4*s + 4", "--kd", "0", "--json"],
                         capsys)
    assert status == 0
    j = json.loads(out)
    assert j["stabilising_kp"] == [[-4.0, None]] and j["bounded"] is False
    status, out, _ = run(["--num", "1", "--den", "s^2 + 0.4*s + 4", "--kd", "0"], capsys)
    assert "stabilising Kp (some Ki stabilises): (-4, inf); unbounded region" in out


def test_box_and_resolution_options(capsys):
    status, out, _ = run(["--num", "1", "--den", "(s+1)^4", "--kd", "0", "--kp-range=-2,5",
                          "--ki-range", "-0.5,2", "--resolution", "31", "--json"], capsys)
    assert status == 0
    j = json.loads(out)
    assert j["bbox"] == {"kp": [-2.0, 5.0], "ki": [-0.5, 2.0]}
    assert j["grid"] == {"kp": 31, "ki": 31}
    assert j["areas"][0] == pytest.approx(10.0 / 3.0, rel=1e-9)
    assert j["tolerance"]["kp"] == pytest.approx(7.0 / (4 * 31))
    # a box that cuts the region: clipped, still the exact Kp range
    status, out, _ = run(["--num", "1", "--den", "(s+1)^4", "--kd", "0", "--kp-range", "0,1",
                          "--json"], capsys)
    j = json.loads(out)
    assert j["clipped"] == [True] and j["stabilising_kp"][0][0] == -1.0


def test_plant_with_zeros_never_in_the_thesis(capsys):
    num, den, kd = [1, -1], [1, 3, 3, 1], -0.2
    status, out, _ = run(["--num", "s - 1", "--den", "(s+1)^3", "--kd", "-0.2",
                          "--point", "-0.5,-0.1", "--json"], capsys)
    assert status == 0
    j = json.loads(out)
    assert j["point_stable"] is (rhp_sympy(num, den, kd, -0.5, -0.1) == 0) is True
    # N(0) = -1 < 0: the stable region has Ki < 0; points well inside are stabilising
    assert len(j["stable_regions"]) == 1 and j["areas"][0] > 0
    ring = np.array(j["stable_regions"][0])
    assert ring[:, 1].max() <= 1e-9
    centre = ring[:-1].mean(axis=0)
    assert rhp_sympy(num, den, kd, *centre) == 0
    # the boundary solves Delta(jw) = 0 for this plant
    w, kp, ki = (np.array(j["boundary"][k], dtype=float) for k in ("w", "Kp", "Ki"))
    s = 1j * w
    n, d = np.polyval(num, s), np.polyval(den, s)
    terms = [s * d, kd * s**2 * n, kp * s * n, ki * n]
    assert np.all(np.abs(sum(terms)) <= 1e-9 * (sum(np.abs(t) for t in terms) + 1e-300))


def test_biproper_and_wmax(capsys):
    status, out, _ = run(["--num", "2 1 3", "--den", "1 2 5", "--kd", "0.5", "--wmax", "3",
                          "--json"], capsys)
    assert status == 0
    j = json.loads(out)
    assert j["wmax"] == 3.0 and max(j["boundary"]["w"]) == pytest.approx(3.0)


def test_no_stable_region_is_not_an_error(capsys):
    # N(0) = 0: s = 0 is a closed-loop root for every gain
    status, out, err = run(["--num", "s", "--den", "(s+1)^2", "--kd", "0", "--point", "1,1",
                            "--json"], capsys)
    assert status == 0 and err == ""
    j = json.loads(out)
    assert j["stable_regions"] == [] and "no stable region" in j["note"]
    assert "N(0) = 0" in j["ki_zero_line"]
    assert j["point_stable"] is False and j["rhp_roots"] >= 1


def test_text_output(capsys):
    status, out, _ = run(["--num", "1", "--den", "(s+1)^4", "--kd", "0", "--point", "0.35,1.1"],
                         capsys)
    assert status == 0
    assert "stable regions: 1" in out and "area 3.33" in out and "NOT stabilising" in out
    assert "closes on Ki = 0 at w = 1" in out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--num", "s^3", "--den", "1 2 1", "--kd", "1"], "improper plant"),
        (["--num", "0", "--den", "1 2 1", "--kd", "1"], "zero gain"),
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--point", "1"], "two numbers"),
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--point", "1,2,3"], "two numbers"),
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--point", "a,b"], "--point"),
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--wmax", "0"], "--wmax must be positive"),
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--wmax", "-2"],
         "--wmax must be positive"),
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--wmax", "inf"], "--wmax"),
        (["--num", "1", "--den", "s^^2", "--kd", "1"], "denominator"),
        (["--num", "1", "--den", "exp(s)", "--kd", "1"], "unknown name"),
        (["--num", "1", "--den", "1 2 1", "--kd", "x"], "--kd"),
        (["--num", "1", "--den", "1 2 1"], "--kd"),
        (["--num", "1", "--den", "5", "--kd", "1"], "constant"),
        (["--num", "1", "--den", "(s+1)^4", "--kd", "0", "--wmax=1e-320"],
         "--wmax must be between 1e-150 and 1e+150"),
        (["--num", "1", "--den", "(s+1)^4", "--kd", "0", "--wmax=1e200"], "--wmax must be"),
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--kp-range", "1,1"], "LO < HI"),
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--kp-range", "2,1"], "LO < HI"),
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--kp-range", "1"], "LO,HI"),
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--ki-range", "a,b"], "--ki-range"),
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--ki-range=-1e308,1e308"],
         "--ki-range [-1e+308, 1e+308] is too wide"),
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--resolution", "7"], "8..2001"),
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--resolution", "2002"], "8..2001"),
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--resolution", "20.5"], "8..2001"),
        (["--num", "1", "--den", "1 2 1", "--kd", "1", "--resolution", "x"], "--resolution"),
    ],
)
def test_errors_are_one_line_exit_2(argv, message, capsys):
    status, out, err = run([*argv, "--json"], capsys)
    assert status == 2 and out == ""
    assert err.startswith("pidkit: error: ") and err.count("\n") == 1
    assert message in err


def _strict(text: str):
    def bad(constant):
        raise ValueError(f"non-strict JSON constant {constant}")
    return json.loads(text, parse_constant=bad)


@pytest.mark.parametrize("argv", [
    ["--num", "1", "--den", "(s+1)^4", "--kd", "0", "--wmax=1e-150"],
    ["--num", "1", "--den", "(s+1)^4", "--kd", "0", "--wmax=1e150"],
    ["--num", "1e300", "--den", "1 1", "--kd", "0"],
    ["--num", "1e-300", "--den", "1 1", "--kd", "0"],
    ["--num", "1", "--den", "1 2 1", "--kd", "1e300"],
    ["--num", "1", "--den", "1 2 1", "--kd", "-1e-300"],
    ["--num", "1", "--den", "1 2 1", "--kd", "0", "--point", "1e300,-1e300"],
    ["--num", "1", "--den", "1 2 1", "--kd", "0", "--ki-range", "0,1e-300"],
    ["--num", "1", "--den", "(s+1)^12", "--kd", "0.5"],
    ["--num", "1e10", "--den", "1 1e-10", "--kd", "1e-10"],
    ["--num", "s^2+1", "--den", "(s^2+1)*(s+1)", "--kd", "0"],
    ["--num", "s+1", "--den", "s+1", "--kd", "0"],
    ["--num", "1", "--den", "s^2", "--kd", "0"],
])
def test_extreme_numbers_exit_0_strict_json_or_exit_2(argv, capsys):
    status, out, err = run([*argv, "--json"], capsys)
    assert status in (0, 2)
    if status == 0:
        j = _strict(out)
        assert err == "" and set(j) >= {"stable_regions", "stabilising_kp", "bbox"}
    else:
        assert out == "" and err.startswith("pidkit: error: ") and err.count("\n") == 1


def test_console_script_subprocess():
    exe = REPO / ".venv" / "bin" / "pidkit"
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "reports"]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    p = subprocess.run([*cmd, "sbl", "--num", "1", "--den", "1 4 6 4 1", "--kd", "0", "--json"],
                       capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["areas"][0] == pytest.approx(10.0 / 3.0, rel=1e-9)
    p = subprocess.run([*cmd, "sbl", "--num", "1", "--den", "1 4 6 4 1", "--kd", "0",
                        "--wmax", "-1"], capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and p.stdout == ""
    p = subprocess.run([*cmd, "sbl", "--num", "1", "--den", "(s+1)^4", "--kd", "0",
                        "--wmax=1e-320", "--json"], capture_output=True, text=True, env=env,
                       timeout=120)
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and p.stdout == ""
    assert "--wmax must be between" in p.stderr
