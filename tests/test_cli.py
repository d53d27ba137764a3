"""The ``pidkit`` dispatcher: one-line errors and exit codes, ``--json``, ``build`` and ``ledger``.

``build`` runs on a fake study and claims file (the pipeline's ``build`` is wrapped so it uses
them); everything else goes through :func:`reports.cli.main` exactly as the console script does.
"""

from __future__ import annotations

import functools
import json
import os
import subprocess
import sys

import pytest

from derive.errors import InputError
from reports import catalogue, cli, pipeline
from reports.study import StudyOutput, StudySpec

CLAIMS = """
[defaults]
tolerance = {rel = 1e-3}

[[claim]]
id = "k/good"
artifact = "Table 7.1"
printed = 0.5
group = "k/good"  # two computations: without it k/good would be "reproduced (group differs)"

[[claim]]
id = "k/bad"
artifact = "Table 7.1"
printed = 1.0
group = "k/bad"
"""

CAT = catalogue.parse("kind\tid\tchapter\tclass\tcaption\nTable\t7.1\t7\tcomputed\tIndices\n",
                      "test")


def fake_study(settings):
    out = StudyOutput()
    out.value("k/good", 0.5)
    out.value("k/bad", 2.0)
    out.artifact("Table 7.1", "regenerated")
    return out


def crashing_study(settings):
    raise ValueError("no convergence")


@pytest.fixture
def fake_build(tmp_path, monkeypatch):
    """Make ``pidkit build`` build one fake study into tmp_path/build; returns a setter."""
    claims = tmp_path / "claims"
    claims.mkdir()
    (claims / "ch7.toml").write_text(CLAIMS, encoding="utf-8")
    root = tmp_path / "src"
    root.mkdir()
    real = pipeline.build

    def use(func):
        reg = {"ch7": [StudySpec("ch7", "fake", "Fake", func, {}, __name__)]}
        monkeypatch.setattr(pipeline, "build", functools.partial(
            real, registry=reg, claims_dir=claims, catalogue=CAT, root=root))

    use(fake_study)
    monkeypatch.setenv("PIDKIT_BUILD_DIR", str(tmp_path / "build"))
    return use


def run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def one_line(err: str) -> str:
    assert err.endswith("\n") and err.count("\n") == 1, repr(err)
    return err.strip()


# --- dispatcher ----------------------------------------------------------------------------------

def test_commands_are_discovered():
    parser = cli.build_parser()
    names = parser._subparsers._group_actions[0].choices
    assert {"build", "ledger"} <= set(names)
    for sub in names.values():
        assert "--json" in sub._option_string_actions


@pytest.mark.parametrize("argv, fragment", [
    ([], "a command is required"),
    (["no-such-command"], "invalid choice: 'no-such-command'"),
    (["build", "--jobs", "0"], "must be an integer >= 1, not 0"),
    (["build", "--jobs", "many"], "must be an integer >= 1, not 'many'"),
    (["ledger", "--status", "fine"], "invalid choice: 'fine'"),
    (["build", "--frobnicate"], "unrecognized arguments: --frobnicate"),
])
def test_usage_errors_are_one_line_exit_2(capsys, argv, fragment):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    line = one_line(err)
    assert line.startswith("pidkit: error: ") and fragment in line


def test_help_exits_0(capsys):
    code, out, _ = run(capsys, "--help")
    assert code == 0 and "build" in out and "ledger" in out


def test_input_error_and_internal_error(capsys, monkeypatch):
    import reports.commands.ledger as ledger_cmd

    def bad_input(args):
        raise InputError("plant is improper:\n  deg num > deg den")

    monkeypatch.setattr(ledger_cmd, "run", bad_input)
    code, out, err = run(capsys, "ledger")
    assert (code, one_line(err)) == (2, "pidkit: error: plant is improper: deg num > deg den")

    def bug(args):
        raise KeyError("oops")

    monkeypatch.setattr(ledger_cmd, "run", bug)
    monkeypatch.delenv("PIDKIT_DEBUG", raising=False)
    code, out, err = run(capsys, "ledger")
    assert (code, one_line(err)) == (1, "pidkit: internal error: KeyError: 'oops'")
    monkeypatch.setenv("PIDKIT_DEBUG", "1")
    code, out, err = run(capsys, "ledger")
    assert code == 1 and "Traceback" in err
    assert err.strip().splitlines()[-1] == "pidkit: internal error: KeyError: 'oops'"


def test_a_broken_command_module_does_not_break_the_others(capsys, monkeypatch):
    real = cli.command_modules
    monkeypatch.setattr(cli, "command_modules",
                        lambda: real() + [("broken", ImportError("no module named numeric.x"))])
    code, out, err = run(capsys, "broken", "--any", "args")
    assert code == 1
    assert one_line(err) == "pidkit: internal error: ImportError: no module named numeric.x"
    code, out, err = run(capsys, "ledger", "--out", "/nonexistent-pidkit")
    assert code == 2  # the other commands still work


# --- build and ledger ---------------------------------------------------------------------------

def test_ledger_without_a_build(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("PIDKIT_BUILD_DIR", str(tmp_path / "nothing"))
    code, out, err = run(capsys, "ledger")
    assert code == 2 and out == ""
    assert one_line(err).startswith("pidkit: error: no build found")
    code, out, err = run(capsys, "ledger", "--json")
    assert code == 2 and out == "" and one_line(err).startswith("pidkit: error: no build found")


def test_build_then_ledger(capsys, fake_build):
    code, out, err = run(capsys, "build")
    assert code == 0  # claims that differ do not fail the build
    assert "claims (2): differs-undiagnosed 1, reproduced 1" in out
    assert "undiagnosed differences (1): k/bad" in out
    assert "cache hits 0, recomputed 1" in out
    code, out, _ = run(capsys, "build", "--json")
    summary = json.loads(out)
    assert code == 0 and out.count("\n") == 1
    assert summary["claims"] == {"differs-undiagnosed": 1, "reproduced": 1}
    assert summary["cache_hits"] == 1 and summary["crashed"] == []

    code, out, _ = run(capsys, "ledger")
    assert code == 0
    lines = out.splitlines()
    assert lines[0].split() == ["id", "printed", "regenerated", "status"]
    assert lines[1].split() == ["k/good", "0.5", "0.5", "reproduced"]
    assert lines[2].split() == ["k/bad", "1", "2", "differs-undiagnosed"]
    code, out, _ = run(capsys, "ledger", "--status", "reproduced", "--json")
    result = json.loads(out)
    assert [c["id"] for c in result["claims"]] == ["k/good"]
    assert result["counts"] == {"differs-undiagnosed": 1, "reproduced": 1}


def test_build_exits_1_when_a_study_crashed(capsys, fake_build):
    fake_build(crashing_study)
    code, out, err = run(capsys, "build")
    assert code == 1
    assert "CRASHED ch7/fake: ValueError: no convergence" in out
    assert "missing claims (2): k/good, k/bad" in out
    code, out, _ = run(capsys, "build", "--json")
    assert code == 1 and json.loads(out)["crashed"][0]["study"] == "ch7/fake"


def test_build_unknown_chapter_is_exit_2(capsys, fake_build):
    code, out, err = run(capsys, "build", "--only", "ch42")
    assert code == 2 and one_line(err).startswith("pidkit: error: unknown chapter 'ch42'")


def test_python_dash_m_reports_is_the_cli(tmp_path):
    env = dict(os.environ, PIDKIT_BUILD_DIR=str(tmp_path))
    r = subprocess.run([sys.executable, "-m", "reports", "ledger"], capture_output=True,
                       text=True, env=env, timeout=120)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("pidkit: error: no build found")
