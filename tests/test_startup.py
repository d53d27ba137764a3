"""Start-up and warm builds (issue 15, item 2): what a command imports, generated code loaded
without SymPy, cache entries read without re-encoding, and a warm build that rewrites nothing
that did not change.

- ``pidkit --help`` and ``pidkit qrawcp ... --json`` with its generated code cached run in a
  subprocess that reports ``sys.modules`` at exit: no SymPy, ``scipy.signal``, matplotlib,
  python-control or panel (``--help``: not even numpy);
- the light command table of :mod:`reports.cli` matches the command modules;
- the SymPy-free number paths of :mod:`derive.parse` agree with the exact parser (property
  tests), and :func:`derive.codegen.generate_cached` hits, misses and repairs as documented;
- a warm build on fake studies leaves the report as it is (inodes and mtimes), a changed study
  rewrites only the files whose bytes changed, and times stay out of the report.

Speed itself is measured in ``benchmarks/bench_startup.py``, never asserted here.
"""

from __future__ import annotations

import argparse
import importlib
import io
import json
import os
import pkgutil
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest
import sympy
from hypothesis import given
from hypothesis import strategies as st

from derive import codegen
from derive.errors import InputError
from derive.parse import (
    parse_float,
    parse_floats,
    parse_number,
    parse_plant,
    parse_plant_floats,
    parse_vector,
)
from reports import cache as cache_mod
from reports import catalogue, cli, pipeline, provenance
from reports.cache import Cache, canonical_json, entry_hash
from reports.study import StudyOutput, StudySpec, setting

REPO = Path(__file__).resolve().parents[1]
#: Libraries that the light paths must not import (the brief's list, plus panel for the GUI).
HEAVY = ("sympy", "scipy.signal", "matplotlib", "control", "panel")


def _loaded(modules: list[str], names) -> list[str]:
    return sorted(n for n in names if n in modules)


def _run_cli(args: list[str], tmp_path: Path, **env) -> tuple[int, str, list[str]]:
    """``pidkit ARGS`` in a fresh interpreter: (exit status, stdout, sorted sys.modules)."""
    out = tmp_path / f"modules-{len(list(tmp_path.glob('modules-*')))}.json"
    code = (
        "import json, runpy, sys\n"
        f"sys.argv = ['pidkit', *{args!r}]\n"
        "status = 0\n"
        "try:\n"
        "    runpy.run_module('reports', run_name='__main__')\n"
        "except SystemExit as exc:\n"
        "    status = exc.code or 0\n"
        f"open({str(out)!r}, 'w').write(json.dumps(sorted(sys.modules)))\n"
        "sys.exit(status)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=REPO, env={**os.environ, "OPENBLAS_NUM_THREADS": "1", **env},
                       timeout=600)
    return r.returncode, r.stdout, json.loads(out.read_text())


# --- what the commands import ------------------------------------------------------------------

def test_help_imports_no_numerical_library(tmp_path):
    code, out, modules = _run_cli(["--help"], tmp_path)
    assert code == 0 and "qrawcp" in out and "build" in out
    assert _loaded(modules, (*HEAVY, "numpy", "scipy", "jinja2")) == []
    assert not any(m.startswith("reports.commands.") for m in modules)


QRAWCP = ["qrawcp", "--num", "1", "--den", "1 2 1", "--kd", "10", "--json"]


def test_qrawcp_with_cached_code_loads_it_without_sympy(tmp_path):
    gen = {"PIDKIT_GEN_DIR": str(tmp_path / "gen")}
    code, first, modules = _run_cli(QRAWCP, tmp_path, **gen)
    assert code == 0 and "sympy" in modules  # nothing cached yet: derived with SymPy
    code, second, modules = _run_cli(QRAWCP, tmp_path, **gen)
    assert code == 0 and second == first
    assert _loaded(modules, HEAVY) == [], "the cached path must import numpy + scipy.linalg only"
    assert "scipy.linalg" in modules  # the LQR (3.9) is solved by SciPy's CARE solver
    assert json.loads(second)["Kd"] == 10.0


def test_qrawcp_lam_rule_auto_and_zeros_also_load_cached_code_without_sympy(tmp_path):
    gen = {"PIDKIT_GEN_DIR": str(tmp_path / "gen")}
    for args in (["qrawcp", "--num", "1", "--den", "1 4 6 4 1", "--json"],
                 ["qrawcp", "--num", "1 2", "--den", "[1, 6, 11, 6]", "--pi", "--json"]):
        code, first, _ = _run_cli(args, tmp_path, **gen)
        assert code == 0
        code, second, modules = _run_cli(args, tmp_path, **gen)
        assert code == 0 and second == first and _loaded(modules, HEAVY) == []


# --- the light command table -------------------------------------------------------------------

def _module_names() -> list[str]:
    import reports.commands as package

    return sorted(m.name for m in pkgutil.iter_modules(package.__path__)
                  if not m.name.startswith("_"))


def test_command_table_matches_the_command_modules():
    assert sorted(cli.COMMANDS) == _module_names()
    for module_name, (name, help_text) in cli.COMMANDS.items():
        module = importlib.import_module(f"reports.commands.{module_name}")
        sub = argparse.ArgumentParser().add_subparsers(parser_class=cli.PidkitParser)
        module.add_parser(sub)
        helps = {a.dest: a.help for a in sub._choices_actions}
        assert helps == {name: help_text}, module_name


def test_top_level_help_is_the_same_whichever_command_is_loaded():
    names = [name for name, _ in cli.COMMANDS.values()]
    texts = {cli.build_parser([]).format_help()}
    texts |= {cli.build_parser([name]).format_help() for name in names}
    assert len(texts) == 1


def test_only_the_named_command_is_imported(tmp_path):
    code, _, modules = _run_cli(["ledger", "--json"], tmp_path,
                                PIDKIT_BUILD_DIR=str(tmp_path / "no-build"))
    assert code == 2  # no build there: one line, exit 2
    assert [m for m in modules if m.startswith("reports.commands.")] == [
        "reports.commands.ledger"]


# --- number paths without SymPy ----------------------------------------------------------------

LITERAL = st.from_regex(r"[+-]?(\d{1,4}(\.\d{0,4})?|\.\d{1,4})([eE][+-]?\d{1,3})?",
                        fullmatch=True)


@st.composite
def coefficient_text(draw):
    items = draw(st.lists(LITERAL, min_size=1, max_size=5))
    style = draw(st.sampled_from([" ", ", ", ","]))
    text = style.join(items)
    if draw(st.booleans()):
        text = f"[{text}]"
    return draw(st.sampled_from(["", " "])) + text + draw(st.sampled_from(["", "  "]))


def _same(fast, exact, *args):
    """``fast(*args) == exact(*args)``, or both raise InputError with the same message."""
    try:
        expected = exact(*args)
    except InputError as exc:
        with pytest.raises(InputError) as got:
            fast(*args)
        assert str(got.value) == str(exc)
        return
    assert fast(*args) == expected


@given(num=coefficient_text(), den=coefficient_text())
def test_plant_floats_agree_with_the_exact_parser(num, den):
    _same(parse_plant_floats, lambda n, d: parse_plant(n, d).as_floats(), num, den)


@given(text=st.one_of(LITERAL, st.sampled_from(["1e400", "1e-400", "-0", " 2.5 ", "1 2", "x",
                                                 "1/3", "2*10^3", "-(0.5)", "", "1.5.3"])))
def test_parse_float_agrees_with_parse_number(text):
    _same(lambda t: parse_float(t, what="--kd"),
          lambda t: float(parse_number(t, what="--kd")), text)


@given(text=coefficient_text())
def test_parse_floats_agrees_with_parse_vector(text):
    _same(parse_floats, lambda t: [float(v) for v in parse_vector(t)], text)


@given(p=st.integers(-10**30, 10**30), q=st.integers(1, 10**30))
def test_exact_to_float_is_sympys_float_in_the_normal_range(p, q):
    """Plant.as_floats converts through Fraction (correctly rounded); for the values a plant
    has (not subnormal) that is the float SymPy's Rational gives."""
    from derive.parse import _to_float

    assert _to_float(Fraction(p, q)) == float(sympy.Rational(p, q)) == _to_float(
        sympy.Rational(p, q))


def test_expressions_still_go_through_the_sympy_parser():
    assert parse_plant_floats("1", "(s+1)^2") == ([1.0], [1.0, 2.0, 1.0])
    with pytest.raises(InputError, match="implicit multiplication"):
        parse_plant_floats("1", "2s + 1")


# --- generated code from its manifest ----------------------------------------------------------

X, Y = sympy.symbols("x y")


@pytest.fixture
def gen(tmp_path, monkeypatch):
    monkeypatch.setenv("PIDKIT_GEN_DIR", str(tmp_path / "gen"))
    codegen.clear_memory_cache()
    yield tmp_path / "gen"
    codegen.clear_memory_cache()


def _builder(calls: list, scale: int = 2):
    def build():
        calls.append(1)
        return ({"r": scale * X * Y + 1}, [X, Y], "demo", {"order": [3, 1, 2], "tex": {"b": "y",
                                                                                      "a": "x"}})
    return build


def test_generate_cached_hits_without_building(gen):
    calls: list = []
    f, meta = codegen.generate_cached("cached_demo", {"n": 1}, _builder(calls))
    assert calls == [1] and float(f(2.0, 3.0)["r"]) == 13.0
    codegen.clear_memory_cache()  # a new process: only the files remain
    g, meta2 = codegen.generate_cached("cached_demo", {"n": 1}, _builder(calls))
    assert calls == [1], "a manifest hit must not derive again"
    assert meta2 == meta and list(meta2["tex"]) == ["b", "a"]  # JSON, order kept
    assert g.source_path == f.source_path and float(g(2.0, 3.0)["r"]) == 13.0


def test_generate_cached_misses_when_the_derivation_changes(gen, monkeypatch):
    calls: list = []
    codegen.generate_cached("cached_demo", {"n": 1}, _builder(calls))
    codegen.clear_memory_cache()
    monkeypatch.setattr(codegen, "derivation_digest", lambda: "another derive/ tree")
    f, _ = codegen.generate_cached("cached_demo", {"n": 1}, _builder(calls, scale=5))
    assert calls == [1, 1] and float(f(2.0, 3.0)["r"]) == 31.0
    codegen.clear_memory_cache()
    codegen.generate_cached("cached_demo", {"n": 2}, _builder(calls))  # another key
    assert calls == [1, 1, 1]


def test_derivation_digest_follows_the_derive_sources(gen, monkeypatch, tmp_path):
    before = codegen.derivation_digest()
    fake = tmp_path / "derive"
    fake.mkdir()
    (fake / "a.py").write_text("x = 1\n")
    monkeypatch.setattr(codegen, "_DERIVE", fake)
    one = codegen.derivation_digest()
    (fake / "a.py").write_text("x = 2\n")
    assert one == codegen.derivation_digest()  # cached per process
    codegen.clear_memory_cache()
    assert len({before, one, codegen.derivation_digest()}) == 3


@pytest.mark.parametrize("damage", ["manifest", "module", "foreign"])
def test_damaged_manifest_or_module_is_rebuilt(gen, damage):
    calls: list = []
    f, _ = codegen.generate_cached("cached_demo", {"n": 1}, _builder(calls))
    manifest = next(gen.glob("cached_demo-*.json"))
    if damage == "manifest":
        manifest.write_text("{not json")
    elif damage == "module":
        Path(f.source_path).write_text("def cached_demo(x, y):\n    return {'r': x * 0}\n")
    else:
        entry = json.loads(manifest.read_text())
        entry["key"]["key"] = {"n": 99}
        manifest.write_text(json.dumps(entry))
    codegen.clear_memory_cache()
    g, _ = codegen.generate_cached("cached_demo", {"n": 1}, _builder(calls))
    assert calls == [1, 1] and float(g(2.0, 3.0)["r"]) == 13.0
    codegen.clear_memory_cache()
    codegen.generate_cached("cached_demo", {"n": 1}, _builder(calls))
    assert calls == [1, 1]  # repaired


def test_qrawcp_designs_are_the_same_from_the_manifest(gen):
    from derive import qrawcp as dq
    from numeric import qrawcp as nq

    assert nq.RULES == dq.RULES
    cases = [(([1.0], [1.0, 2.0, 1.0]), {"kd": 10.0}),
             (([1.0], [1.0, 4.0, 6.0, 4.0, 1.0]), {}),
             (([1.0], [1.0, 4.0, 6.0, 4.0, 1.0]), {"lam_rule": "coefficient"}),
             (([2.0], [1.0, 3.0, 3.0, 1.0]), {"pi": True}),
             (([1.0, 2.0], [1.0, 6.0, 11.0, 6.0]), {"lam_rule": "value:-3"}),
             (([1.0], [1.0, 0.0, -1.0]), {})]  # unstable open loop: the auto search

    def designs():
        nq.matching_record.cache_clear()
        nq.gain_function.cache_clear()
        codegen.clear_memory_cache()
        return [nq.design(*plant, **kw).to_json() for plant, kw in cases]

    derived = designs()
    assert list(gen.glob("qrawcp_*.json")), "manifests written"
    dq._matching.cache_clear()
    assert designs() == derived
    nq.matching_record.cache_clear()
    with pytest.raises(InputError, match="rule kd applies to 2nd-order plants only"):
        nq.design([1.0], [1.0, 3.0, 3.0, 1.0], kd=1.0)  # no manifest for an invalid matching


# --- cache entries read without re-encoding ----------------------------------------------------

def test_a_stored_entry_is_read_without_re_encoding(tmp_path, monkeypatch):
    c = Cache(tmp_path)
    payload = {"values": {"a": {"x": [1.5, "inf", None, "µ"]}}, "b": list(range(5))}
    assert c.store("k", payload)
    stored = c.hashes["k"]
    monkeypatch.setattr(cache_mod, "canonical_json", _refuse)
    fresh = Cache(tmp_path)
    assert fresh.load("k") == payload and fresh.hashes["k"] == stored
    assert fresh.probe("k") == stored


def _refuse(obj):
    raise AssertionError("a cache hit must not re-encode its payload")


def test_an_entry_in_another_layout_still_goes_through_the_full_check(tmp_path):
    payload = {"z": 1, "a": [1, 2]}
    text = canonical_json(payload)
    (tmp_path / "k.json").write_text(json.dumps(
        {"sha256": entry_hash("k", text), "payload": payload, "key": "k"}, indent=2))
    c = Cache(tmp_path)
    assert c.probe("k") is None  # not the layout store() writes: the warm check declines
    assert c.load("k") == payload and c.hits == 1  # the full check accepts it
    (tmp_path / "j.json").write_text(
        '{"key":"j","payload":{"a":NaN},"sha256":"' + entry_hash("j", '{"a":NaN}') + '"}\n')
    assert c.load("j") is None and c.probe("j") is not None  # NaN is not JSON: refused


# --- warm builds on fake studies ---------------------------------------------------------------

CATALOGUE = catalogue.parse(
    "kind\tid\tchapter\tclass\tcaption\n"
    "Table\t7.1\t7\tcomputed\tIndices\nFigure\t7.1\t7\tcomputed\tResponses\n"
    "Table\t7.2\t7\tcomputed\tGains\n", "test-catalogue")
CLAIMS = """
[[claim]]
id = "w/a"
artifact = "Table 7.1"
printed = 0.5
tolerance = {rel = 1e-3}

[[claim]]
id = "w/b"
artifact = "Table 7.2"
printed = 2.0
tolerance = {rel = 1e-3}
"""


def study_a(settings):
    out = StudyOutput()
    out.value("w/a", 0.5)
    out.table("Table 7.1", "Indices", ["case", "ISE"], [["x", {"claim": "w/a"}]])
    out.figure("Figure 7.1", "Responses", [{"title": "(a)", "xlabel": "t", "ylabel": "y",
                                            "series": [{"label": "y", "x": [0, 1, 2],
                                                        "y": [0, 0.8, 1.0], "style": "-"}]}])
    out.artifact("Table 7.1", "regenerated")
    out.artifact("Figure 7.1", "regenerated")
    return out


def study_b(settings):
    out = StudyOutput()
    gain = settings["gain"]["value"]
    out.value("w/b", gain)
    out.table("Table 7.2", "Gains", ["k"], [[{"claim": "w/b"}]])
    out.artifact("Table 7.2", "regenerated")
    return out


def _registry(gain: float = 2.0) -> dict:
    return {"ch7": [
        StudySpec("ch7", "a", "7.1 A", study_a, {}, __name__),
        StudySpec("ch7", "b", "7.2 B", study_b, {"gain": setting(gain, "the gain")}, __name__)]}


@pytest.fixture
def project(tmp_path, project_dirs):
    claims, root = project_dirs(tmp_path, {"ch7.toml": CLAIMS})
    return {"registry": _registry(), "claims_dir": claims, "catalogue": CATALOGUE, "root": root,
            "out": tmp_path / "build"}


def _files(report: Path) -> dict[str, tuple[bytes, int, int]]:
    """{relative path: (bytes, inode, mtime_ns)} of every file of the report."""
    out = {}
    for p in sorted(report.rglob("*")):
        if p.is_file():
            st = p.stat()
            out[p.relative_to(report).as_posix()] = (p.read_bytes(), st.st_ino, st.st_mtime_ns)
    return out


def test_a_warm_build_rewrites_nothing(project):
    first = pipeline.build(**project)
    assert not first.unchanged and first.cache_misses == 2
    before = _files(project["out"] / "report")
    assert pipeline.MANIFEST in before
    warm = pipeline.build(**project)
    assert warm.unchanged and (warm.cache_hits, warm.cache_misses) == (2, 0)
    assert warm.summary == first.summary and warm.figure_cache_hits == 1
    assert _files(project["out"] / "report") == before  # bytes, inodes and mtimes


def test_a_rebuild_with_work_to_do_keeps_the_files_that_did_not_change(project):
    pipeline.build(**project)
    before = _files(project["out"] / "report")
    fresh = pipeline.build(use_cache=False, **project)  # everything recomputed and rendered
    assert not fresh.unchanged and fresh.cache_hits == 0
    assert _files(project["out"] / "report") == before


def test_a_changed_study_rewrites_only_the_files_that_changed(project):
    pipeline.build(**project)
    before = _files(project["out"] / "report")
    project["registry"] = _registry(gain=2.5)  # study b's settings: its key changes
    result = pipeline.build(**project)
    assert (result.cache_hits, result.cache_misses) == (1, 1) and not result.unchanged
    after = _files(project["out"] / "report")
    assert set(after) == set(before)
    changed = {f for f in after if after[f][0] != before[f][0]}
    for f in after:  # a file keeps its inode and mtime exactly when its bytes are the same
        assert (after[f][1:] == before[f][1:]) == (f not in changed), f
    assert {"tables/table-7.2.csv", "ledger.json", pipeline.MANIFEST} <= changed
    assert not changed & {"tables/table-7.1.csv", "tables/table-7.1.tex",
                          "figures/figure-7.1.svg", "style.css"}


def test_an_edited_report_file_is_written_again(project):
    pipeline.build(**project)
    page = project["out"] / "report" / "ch7.html"
    good = page.read_bytes()
    page.write_text("edited by hand", encoding="utf-8")
    result = pipeline.build(**project)
    assert not result.unchanged and page.read_bytes() == good


def test_an_interrupted_rebuild_leaves_the_linked_report_whole(project, monkeypatch):
    pipeline.build(**project)
    before = _files(project["out"] / "report")

    def interrupted(*args, **kw):
        raise KeyboardInterrupt  # after the unchanged files were linked, before the swap

    monkeypatch.setattr(pipeline, "write_manifest", interrupted)
    with pytest.raises(KeyboardInterrupt):
        pipeline.build(use_cache=False, **project)
    assert _files(project["out"] / "report") == before
    assert [p.name for p in project["out"].iterdir() if p.name.startswith(".report-")] == []


def test_times_are_reported_but_kept_out_of_the_report(project):
    first = pipeline.build(**project)
    rows = {t["study"]: t for t in first.timings}
    assert set(rows) == {"ch7/a", "ch7/b"} and not rows["ch7/a"]["cached"]
    assert rows["ch7/a"]["computed_seconds"] == rows["ch7/a"]["seconds"] >= 0.0
    saved = json.loads((project["out"] / provenance.TIMINGS).read_text())
    assert set(saved["studies"]) == {"ch7/a", "ch7/b"} and "not part of" in saved["note"]
    warm = pipeline.build(**project)
    again = {t["study"]: t for t in warm.timings}
    assert again["ch7/a"]["cached"]
    assert again["ch7/a"]["computed_seconds"] == rows["ch7/a"]["computed_seconds"]
    report = project["out"] / "report"
    assert not list(report.rglob(provenance.TIMINGS))
    for p in report.rglob("*.json"):
        assert "seconds" not in p.read_text(encoding="utf-8"), p
    assert warm.to_dict()["timings"] == warm.timings


def test_the_study_registry_is_remembered(project, monkeypatch):
    calls = []
    registry = project.pop("registry")

    def discover():
        calls.append(1)
        return registry, []

    monkeypatch.setattr(pipeline, "discover", discover)
    first = pipeline.build(**project)
    assert calls == [1]
    warm = pipeline.build(**project)
    assert calls == [1] and warm.unchanged  # neither discovered nor imported
    sources = cache_mod.source_digest(project["root"])
    records = pipeline.known_registry(project["out"], sources, cache_mod.library_versions())
    assert [(r.key, r.title, r.function, r.settings) for r in records["ch7"]] == [
        ("ch7/a", "7.1 A", "study_a", {}),
        ("ch7/b", "7.2 B", "study_b", {"gain": {"value": 2.0, "reason": "the gain"}})]
    assert pipeline.known_registry(project["out"], "other sources", {}) is None
    (project["root"] / "derive" / "a.py").write_text("x = 2\n", encoding="utf-8")
    changed = pipeline.build(**project)  # other sources: discovered again, recomputed
    assert calls == [1, 1] and changed.cache_misses == 2
    assert changed.summary == first.summary


# --- progress ----------------------------------------------------------------------------------

class _Stream(io.StringIO):
    def __init__(self, tty: bool):
        super().__init__()
        self.tty = tty

    def isatty(self):
        return self.tty


@pytest.mark.parametrize("tty", [False, True])
def test_progress_names_the_studies_and_their_times(project, monkeypatch, tty):
    stream = _Stream(tty)
    monkeypatch.setattr(sys, "stderr", stream)
    pipeline.build(progress=True, **project)
    text = stream.getvalue()
    assert "ch7/a" in text and "ch7/b" in text and " s" in text
    if not tty:
        lines = text.splitlines()
        assert lines[0].startswith("pidkit build: [1/2] ch7/a ") and lines[0].endswith(" s")
        assert lines[1].startswith("pidkit build: [2/2] ch7/b ")
    else:
        assert "pidkit build" in text and "\r" in text  # tqdm's bar
    stream.truncate(0)
    stream.seek(0)
    pipeline.build(progress=True, **project)  # nothing to compute: nothing to show
    assert stream.getvalue() == ""


def test_no_progress_without_the_flag(project, capsys):
    pipeline.build(**project)
    assert capsys.readouterr().err == ""
