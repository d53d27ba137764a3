"""``pidkit plant new`` and ``pidkit plant analyse`` through the dispatcher (reports.cli.main)
and once as a subprocess."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from numeric import plant_analysis as pa
from reports import cli

REPO = Path(__file__).resolve().parents[1]
DC = REPO / "examples" / "dc_motor.toml"


@pytest.fixture(autouse=True)
def _isolated(tmp_path, monkeypatch):
    monkeypatch.setenv("PIDKIT_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("PIDKIT_GEN_DIR", str(tmp_path / "gen"))
    monkeypatch.setattr(pa, "SBL_RESOLUTION", 61)
    monkeypatch.setattr(pa, "COMMON_RESOLUTION", 41)
    monkeypatch.chdir(tmp_path)


def run(argv, capsys):
    status = cli.main(["plant", *argv])
    out, err = capsys.readouterr()
    return status, out, err


def test_new_writes_a_template_that_analyses(tmp_path, capsys):
    status, out, err = run(["new", "my rig", "--json"], capsys)
    assert status == 0 and err == ""
    j = json.loads(out)
    path = tmp_path / "my rig.toml"
    assert j["written"] == "my rig.toml" and path.is_file()
    text = path.read_text(encoding="utf-8")
    assert text.startswith("#") and 'name = "my rig"' in text and "[controller]" in text
    status, out, err = run(["new", "my rig"], capsys)
    assert status == 2 and "exists (use --force to overwrite)" in err and out == ""
    path.write_text("changed", encoding="utf-8")
    status, out, err = run(["new", "my rig", "--force"], capsys)
    assert status == 0 and "wrote my rig.toml" in out and path.read_text() == text
    status, out, err = run(["analyse", str(path), "--json"], capsys)
    assert status == 0, err
    j = json.loads(out)
    assert j["cross_checks_agree"] and j["bounds"]["m"]["stable_intervals"]
    assert j["plant"]["name"] == "my rig"


def test_new_out_and_bad_names(tmp_path, capsys):
    status, out, _ = run(["new", "x", "--out", str(tmp_path / "sub.toml"), "--json"], capsys)
    assert status == 0 and (tmp_path / "sub.toml").is_file()
    status, _, err = run(["new", "a/b"], capsys)
    assert status == 2 and "not a plain file name" in err
    status, _, err = run(["new", 'quote " and \\ backslash', "--out", "q.toml"], capsys)
    assert status == 0
    import tomllib

    assert tomllib.loads((tmp_path / "q.toml").read_text())["name"] == 'quote " and \\ backslash'


def test_analyse_dc_motor_json_and_cache(capsys):
    status, out, err = run(["analyse", str(DC), "--json"], capsys)
    assert status == 0 and err == ""
    j = json.loads(out)
    assert {"design", "bounds", "kharitonov", "sbl", "adaptive_law", "specs",
            "cross_checks"} <= set(j)
    assert {"Kp", "Ki", "Kd", "lam", "rule", "stable", "closed_loop_poles"} <= set(j["design"])
    assert {"stable_intervals", "critical_values"} <= set(j["bounds"]["J"])
    assert {"coefficient_intervals", "stable", "box_stable"} <= set(j["kharitonov"])
    assert j["cached"] is False
    status, out2, err = run(["analyse", str(DC), "--json"], capsys)
    j2 = json.loads(out2)
    assert status == 0 and j2["cached"] is True
    for k in ("design", "bounds", "kharitonov", "cross_checks", "specs"):
        assert j2[k] == j[k]
    status, text, _ = run(["analyse", str(DC)], capsys)
    assert status == 0 and "DC motor, position" in text and "cross-checks:" in text


def test_changed_file_is_not_served_from_the_cache(tmp_path, capsys):
    f = tmp_path / "p.toml"
    f.write_text('[plant]\nnum = "1"\nden = "(s+1)*(s+2)*(s+3)"\n[design]\nlam_rule = "s3"\n')
    status, out, _ = run(["analyse", str(f), "--json"], capsys)
    j1 = json.loads(out)
    f.write_text('[plant]\nnum = "2"\nden = "(s+1)*(s+2)*(s+3)"\n[design]\nlam_rule = "s3"\n')
    status, out, _ = run(["analyse", str(f), "--json"], capsys)
    j2 = json.loads(out)
    assert j2["cached"] is False and j2["plant"]["nominal"]["num"] == [2.0]
    assert j1["design"]["Kp"] != j2["design"]["Kp"]
    status, out, _ = run(["analyse", str(f), "--json"], capsys)
    assert json.loads(out)["cached"] is True
    status, out, _ = run(["analyse", str(f), "--json", "--no-cache"], capsys)
    assert json.loads(out)["cached"] is False


@pytest.mark.parametrize("text, needle", [
    ('[plant]\nnum = "K"\nden = "s + 1"\n', "plant.num: unknown name 'K'"),
    ('[plant]\nnum = "s^3"\nden = "s + 1"\n', "plant.num: improper plant"),
    ('[plant]\nnum = "1"\nden = "J*s + 1"\n[parameters]\nJ = {nominal = 1, interval = [2, 1]}\n',
     "parameters.J.interval: empty interval"),
    ('[plant]\nnum = "1"\nden = "J*s + 1"\n[parameters]\nJ = {nominal = 3, interval = [1, 2]}\n',
     "parameters.J: the nominal value 3 lies outside its interval"),
    ('[plant]\nnum = "1"\nden = "J*s + 1"\n[parameters]\nJ = nan\n', "parameters.J: numbers "
     "must be finite"),
    ('[plant]\nnum = "1"\nden = "J*s + 1"\n[parameters]\nJ = {nominal = 1, interval = [-1, 2]}\n',
     "plant.den: the leading coefficient J of s^1 vanishes"),
    ('[plant]\nnum = "1"\nden = "s^2 + 1"\n[design]\nq = [1]\n', "design.q: has 1 entries"),
    ('[plant]\nnum = "1"\nden = "s^2 + 1"\n[design]\nr = -1\n', "design.r: must be positive"),
    ('[plant]\nnum = "1"\nden = "s^2 + 1"\n[design]\nlam_rule = "x"\n', "design.lam_rule"),
    ('[plant]\nnum = "1"\nden = "s^2 + 1"\n[analysis]\nbounds = ["Q"]\n',
     "analysis.bounds: unknown parameter 'Q'"),
    ('[plant]\nnum = "1"\nden = "s^2 + 1"\n[anaylsis]\n', "anaylsis: unknown key"),
    ('[plant\nnum = "1"', "not valid TOML"),
])
def test_bad_files_exit_2_with_one_line(tmp_path, capsys, text, needle):
    f = tmp_path / "bad.toml"
    f.write_text(text, encoding="utf-8")
    status, out, err = run(["analyse", str(f), "--json"], capsys)
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("pidkit: error: ")
    assert str(f) in err and needle in err, err


def test_missing_file_and_subcommand(capsys):
    status, _, err = run(["analyse", "nope.toml"], capsys)
    assert status == 2 and "nope.toml: file not found" in err
    status, _, err = run([], capsys)
    assert status == 2 and "plant needs a subcommand" in err


def test_subprocess(tmp_path):
    env = dict(os.environ, PIDKIT_CACHE_DIR=str(tmp_path / "c"), PIDKIT_GEN_DIR=str(tmp_path / "g"))
    p = subprocess.run([sys.executable, "-m", "reports", "plant", "analyse",
                        str(REPO / "examples" / "mass_spring_damper.toml"), "--json"],
                       capture_output=True, text=True, env=env, cwd=REPO, timeout=900)
    assert p.returncode == 0, p.stderr
    j = json.loads(p.stdout)
    assert j["cross_checks_agree"] and j["kharitonov"]["box_method"].startswith("edge theorem")
