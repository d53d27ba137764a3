"""``docs/own-plant.md`` runs as written: its plant file is written, every ``$ pidkit ...``
command of its console blocks runs through the dispatcher (:func:`reports.cli.main`) with exit
status 0 and prints the output lines shown (in order; ``...`` elides lines), and its Python
blocks run in order in one namespace (our own document, so ``exec`` is fine here)."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from reports import cli

REPO = Path(__file__).resolve().parents[1]
DOC = REPO / "docs" / "own-plant.md"
README = REPO / "README.md"
FENCE = re.compile(r"^```(\w+)[^\n]*\n(.*?)^```\s*$", re.S | re.M)


def blocks(text: str) -> list[tuple[str, str]]:
    """``(language, body)`` of every fenced block, in order."""
    return [(m.group(1), m.group(2)) for m in FENCE.finditer(text)]


def console_steps(body: str) -> list[tuple[list[str], list[str]]]:
    """``(argv, expected output lines)`` of each ``$ pidkit ...`` line of a console block."""
    steps: list[tuple[list[str], list[str]]] = []
    for line in body.splitlines():
        if line.startswith("$ "):
            argv = shlex.split(line[2:])
            assert argv[0] == "pidkit", f"not a pidkit command: {line}"
            steps.append((argv[1:], []))
        elif line.strip():
            assert steps, f"output before any command: {line}"
            steps[-1][1].append(line)
    return steps


def in_order(expected: list[str], actual: list[str]) -> str | None:
    """``None`` if every expected line (``...`` elides any lines) is an actual line, in order;
    else the first one missing."""
    it = iter(actual)
    for want in expected:
        if want.strip() == "...":
            continue
        if not any(got.rstrip() == want.rstrip() for got in it):
            return want
    return None


def test_in_order_can_fail():
    assert in_order(["a", "...", "c"], ["a", "b", "c"]) is None
    assert in_order(["c", "a"], ["a", "b", "c"]) == "a"
    assert in_order(["x"], ["a"]) == "x"


def test_the_blocks_are_found():
    text = DOC.read_text(encoding="utf-8")
    kinds = [k for k, _ in blocks(text)]
    assert kinds.count("toml") == 1 and kinds.count("console") >= 2
    assert kinds.count("python") >= 2
    steps = [s for k, b in blocks(text) if k == "console" for s in console_steps(b)]
    assert [s[0][:2] for s in steps] == [["plant", "analyse"], ["plant", "report"]]


def test_readme_links_the_tutorial_and_docs_stand_alone():
    readme = README.read_text(encoding="utf-8")
    assert "docs/own-plant.md" in readme and "## Your own plant" in readme
    for page in [README, *sorted((REPO / "docs").glob("*.md"))]:
        for line in page.read_text(encoding="utf-8").splitlines():
            if "../shared" in line:
                assert "steering notes" in line, f"{page.name}: points users to ../shared"


def test_tutorial_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("PIDKIT_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("PIDKIT_GEN_DIR", str(tmp_path / "gen"))
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    namespace: dict = {"__name__": "tutorial"}
    for kind, body in blocks(DOC.read_text(encoding="utf-8")):
        if kind == "toml":
            m = re.match(r"# file: (\S+)\n", body)
            assert m, "the plant file block starts with '# file: NAME'"
            (work / m.group(1)).write_text(body, encoding="utf-8")
        elif kind == "console":
            for argv, expected in console_steps(body):
                status = cli.main(argv)
                out, err = capsys.readouterr()
                assert status == 0, f"pidkit {' '.join(argv)}: exit {status}: {err}"
                missing = in_order(expected, out.splitlines())
                assert missing is None, f"pidkit {' '.join(argv)}: not in its output: " \
                                        f"{missing!r}\n{out}"
        elif kind == "python":
            exec(compile(body, f"{DOC.name} (python block)", "exec"), namespace)  # noqa: S102
        else:
            pytest.fail(f"unexpected block {kind!r} in {DOC.name}")
    report = work / "tank-report" / "report"
    assert (report / "index.html").is_file() and (report / "ledger.json").is_file()
    assert "Heated tank" in (report / "index.html").read_text(encoding="utf-8")
