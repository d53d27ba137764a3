"""reports/cache.py under hostile entries (issue 10, item 8): an entry is bound to its key and its
payload's shape is checked; special files in the cache are never opened or followed; a cache
that cannot be read or written costs one warning line, never the build.

Fake studies in tmp_path (as tests/test_pipeline.py does), so the real repository's sources and
cache are not involved.  Every hostile case checks the three promises: the build succeeds, the
report is byte-identical to a clean build's, and exactly one warning line names the entry.
"""

from __future__ import annotations

import errno
import json
import os
import threading
from pathlib import Path

import pytest

from derive.codegen import SpecialFileError, read_regular_file
from reports import cache as cache_mod
from reports import catalogue, pipeline
from reports.cache import Cache, Warnings, canonical_json, entry_hash, sha256_text
from reports.study import StudyOutput, StudySpec

CATALOGUE = catalogue.parse(
    "kind\tid\tchapter\tclass\tcaption\nTable\t7.1\t7\tcomputed\tIndices\n", "test-catalogue")

CLAIMS = """
[defaults]
tolerance = {rel = 1e-3}

[[claim]]
id = "r/a"
artifact = "Table 7.1"
printed = 0.5

[[claim]]
id = "r/b"
artifact = "Table 7.1"
printed = 2.0

[[claim]]
id = "r/c"
artifact = "Table 7.1"
printed = 3.0
"""

#: Seconds a read of a FIFO or device may take before the test calls it blocked.
NO_BLOCK_SECONDS = 20.0


def study_a(settings):
    out = StudyOutput()
    out.value("r/a", 0.5)
    out.table("Table 7.1", "Indices", ["case", "a"], [["x", {"claim": "r/a"}]])
    out.artifact("Table 7.1", "regenerated")
    return out


def study_b(settings):
    out = StudyOutput()
    out.value("r/b", 2.0)
    return out


def study_c(settings):
    out = StudyOutput()
    out.value("r/c", 3.0)
    return out


@pytest.fixture
def project(tmp_path, project_dirs):
    claims, root = project_dirs(tmp_path, {"ch7.toml": CLAIMS})
    reg = {"ch7": [StudySpec("ch7", n, f"7.{i} Study {n}", f, {}, __name__)
                   for i, (n, f) in enumerate((("a", study_a), ("b", study_b), ("c", study_c)))]}
    return {"registry": reg, "claims_dir": claims, "catalogue": CATALOGUE, "root": root,
            "out": tmp_path / "build"}


def tree(path: Path) -> dict[str, bytes]:
    return {p.relative_to(path).as_posix(): p.read_bytes()
            for p in sorted(path.rglob("*")) if p.is_file()}


def keys_of(project) -> dict[str, str]:
    doc = json.loads((project["out"] / "report" / "ledger.json").read_text(encoding="utf-8"))
    return {k: s["cache_key"] for k, s in doc["provenance"]["studies"].items()}


@pytest.fixture
def built(project, capsys):
    """A clean build: (project, its report files, study key -> cache key)."""
    first = pipeline.build(**project)
    assert first.warnings == [] and first.cache_misses == 3
    capsys.readouterr()
    return project, tree(project["out"] / "report"), keys_of(project)


def rebuild(project, capsys, expect_warnings: int, **kw):
    result = pipeline.build(**project, **kw)
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("pidkit: warning: ")]
    assert len(lines) == expect_warnings == len(result.warnings), err
    return result, lines


def entry(key: str, payload, bind_key: str | None = None) -> str:
    text = canonical_json(payload)
    return json.dumps({"key": bind_key or key, "payload": payload,
                       "sha256": entry_hash(bind_key or key, text)})


# --- key binding and payload shape ------------------------------------------------------------

def test_another_keys_entry_copied_over_is_recomputed(built, capsys):
    project, before, keys = built
    c = project["out"] / "cache"
    (c / f"{keys['ch7/a']}.json").write_bytes((c / f"{keys['ch7/b']}.json").read_bytes())
    result, lines = rebuild(project, capsys, 1)
    assert (result.cache_hits, result.cache_misses) == (2, 1)
    assert "belongs to another key" in lines[0] and keys["ch7/a"] in lines[0]
    assert tree(project["out"] / "report") == before
    again = pipeline.build(**project)  # overwritten with the right entry: a hit, no warning
    assert (again.cache_hits, again.warnings) == (3, [])


def test_copied_entry_with_a_self_consistent_hash_is_still_recomputed(built, capsys):
    """The old format's attack: another key's payload with a hash that matches the payload
    alone.  Binding the hash to the key (and storing the key) refuses it."""
    project, before, keys = built
    c = project["out"] / "cache"
    other = json.loads((c / f"{keys['ch7/b']}.json").read_text())["payload"]
    text = canonical_json(other)
    (c / f"{keys['ch7/a']}.json").write_text(json.dumps(
        {"key": keys["ch7/a"], "payload": other, "sha256": sha256_text(text)}))
    _, lines = rebuild(project, capsys, 1)
    assert "does not match its hash" in lines[0]
    assert tree(project["out"] / "report") == before


@pytest.mark.parametrize("payload, why", [
    ({}, "missing 'artifacts'"),
    ({"values": {}, "tables": [], "figures": [], "artifacts": [], "sections": []}, "empty"),
    ({"values": {"r/a": 0.5}, "tables": [], "figures": [], "artifacts": [], "sections": []},
     "value 'r/a': float, not an object"),
    ({"values": {"r/a": {"regenerated": 0.5}}, "tables": [], "figures": [], "artifacts": [],
      "sections": []}, "no 'corrected'"),
    ({"values": {}, "tables": [{"id": "T", "title": "t", "columns": [], "rows": [1],
                                "notes": ""}], "figures": [], "artifacts": [], "sections": []},
     "a row is not a list"),
    ({"values": {}, "tables": [], "figures": [], "sections": [],
      "artifacts": [{"id": "Table 7.1", "status": "great", "reason": ""}]}, "unknown status"),
    ([1, 2, 3], "a list, not an object"),
    ("svg", "a str, not an object"),
])
def test_well_formed_entry_with_a_wrong_payload_shape_is_recomputed(built, capsys, payload, why):
    """Correctly keyed and hashed, but not a study result the report can use (an empty payload
    would silently remove the study's content from the report)."""
    project, before, keys = built
    path = project["out"] / "cache" / f"{keys['ch7/a']}.json"
    path.write_text(entry(keys["ch7/a"], payload))
    result, lines = rebuild(project, capsys, 1)
    assert result.cache_misses == 1 and "invalid payload" in lines[0] and why in lines[0]
    assert tree(project["out"] / "report") == before
    assert json.loads(path.read_text())["payload"]["values"]["r/a"]["regenerated"] == 0.5


@pytest.mark.parametrize("text, why", [
    ("{not json", "is not valid JSON"),
    (b"\xff\xfe".decode("latin-1"), "is not valid JSON"),
    ('{"payload": {}, "sha256": "x"}', "is not a cache entry"),
    ("[]", "is not a cache entry"),
    ("", "is not valid JSON"),
])
def test_corrupt_entries_are_recomputed_with_one_warning(built, capsys, text, why):
    project, before, keys = built
    (project["out"] / "cache" / f"{keys['ch7/b']}.json").write_text(text, encoding="latin-1")
    _, lines = rebuild(project, capsys, 1)
    assert why in lines[0]
    assert tree(project["out"] / "report") == before


def test_empty_results_are_not_cached(project):
    project["registry"]["ch7"].append(
        StudySpec("ch7", "empty", "7.9 Empty", _empty_study, {}, __name__))
    first = pipeline.build(**project)
    second = pipeline.build(**project)
    assert (first.cache_misses, second.cache_hits, second.cache_misses) == (4, 3, 1)
    assert second.warnings == []


def _empty_study(settings):
    return StudyOutput()


# --- special files, unreadable and read-only caches -------------------------------------------

def _in_thread(fn):
    """Run ``fn`` in a daemon thread; fail (instead of hanging) if it blocks."""
    box = {}

    def target():
        try:
            box["value"] = fn()
        except BaseException as exc:  # noqa: BLE001 - re-raised below
            box["error"] = exc

    th = threading.Thread(target=target, daemon=True)
    th.start()
    th.join(NO_BLOCK_SECONDS)
    assert not th.is_alive(), "blocked"
    if "error" in box:
        raise box["error"]
    return box["value"]


@pytest.mark.parametrize("kind", ["directory", "fifo", "symlink-to-device", "symlink-to-file",
                                  "socket"])
def test_special_file_in_place_of_an_entry_is_absent(built, capsys, kind, tmp_path,
                                                     monkeypatch):
    project, before, keys = built
    path = project["out"] / "cache" / f"{keys['ch7/c']}.json"
    good = path.read_bytes()
    path.unlink()
    sock = None
    if kind == "directory":
        path.mkdir()
        (path / "x").write_text("inside")
    elif kind == "fifo":
        os.mkfifo(path)  # opening it for reading without O_NONBLOCK would wait for a writer
    elif kind == "symlink-to-device":
        path.symlink_to("/dev/zero")  # reading it would never end
    elif kind == "symlink-to-file":
        (tmp_path / "elsewhere.json").write_bytes(good)
        path.symlink_to(tmp_path / "elsewhere.json")
    else:
        import socket

        sock = socket.socket(socket.AF_UNIX)
        monkeypatch.chdir(path.parent)  # a socket's path is limited to ~100 bytes
        sock.bind(path.name)
    try:
        result = _in_thread(lambda: pipeline.build(**project))
    finally:
        if sock is not None:
            sock.close()
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("pidkit: warning: ")]
    assert len(lines) == 1 and len(result.warnings) == 1, err
    assert keys["ch7/c"] in lines[0]
    assert {"directory": "is a directory", "fifo": "is a FIFO", "socket": "is a socket",
            "symlink-to-device": "is a symlink",
            "symlink-to-file": "is a symlink"}[kind] in lines[0]
    assert result.cache_misses == 1 and result.crashed == []
    assert tree(project["out"] / "report") == before
    if kind != "directory":  # replaced by a fresh regular entry (a symlink itself, not its target)
        assert path.is_file() and not path.is_symlink() and path.read_bytes() == good
        if kind == "symlink-to-file":
            assert (tmp_path / "elsewhere.json").read_bytes() == good
        again = pipeline.build(**project)
        assert (again.cache_hits, again.warnings) == (3, [])
    else:  # the folder cannot be replaced: still one warning per build, never an error
        again, _ = rebuild(project, capsys, 1)
        assert again.crashed == [] and tree(project["out"] / "report") == before


def test_unreadable_entry_is_absent(built, capsys, monkeypatch):
    """Reading fails (EACCES as for a user without read permission; root reads anyway, so the
    failure is injected at the read)."""
    project, before, keys = built
    real = cache_mod.read_regular_file
    bad = str(project["out"] / "cache" / f"{keys['ch7/a']}.json")

    def read(path, limit):
        if str(path) == bad:
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return real(path, limit)

    monkeypatch.setattr(cache_mod, "read_regular_file", read)
    result, lines = rebuild(project, capsys, 1)
    assert "cannot be read (permission denied)" in lines[0] and bad in lines[0]
    assert result.cache_misses == 1 and tree(project["out"] / "report") == before


def test_unreadable_cache_folder_is_one_warning(built, capsys, monkeypatch):
    """Every entry fails alike (a folder the user may not search): one line, not one per
    study."""
    project, before, _ = built

    def read(path, limit):
        raise PermissionError(errno.EACCES, "Permission denied", str(path))

    monkeypatch.setattr(cache_mod, "read_regular_file", read)
    result, lines = rebuild(project, capsys, 1)
    assert result.cache_misses == 3 and "cannot be read (permission denied)" in lines[0]
    assert tree(project["out"] / "report") == before


@pytest.mark.parametrize("error", [
    PermissionError(errno.EACCES, "Permission denied"),
    OSError(errno.EROFS, "Read-only file system"),
    OSError(errno.ENOSPC, "No space left on device"),
])
def test_read_only_cache_costs_one_warning_not_the_build(project, capsys, monkeypatch, error):
    def refuse(path, text):
        raise error

    monkeypatch.setattr(cache_mod, "atomic_write_text", refuse)
    result, lines = rebuild(project, capsys, 1)  # three studies and a figure-less report
    assert result.crashed == [] and (project["out"] / "report" / "ledger.json").is_file()
    assert lines[0] == (f"pidkit: warning: cannot write the cache {project['out'] / 'cache'}: "
                        f"{error.strerror.lower()} (fresh results are not cached)")


def test_cache_folder_that_is_a_file(project, capsys):
    (project["out"]).mkdir()
    (project["out"] / "cache").write_text("not a folder")
    for use_cache in (True, False):  # read and write, or only write: one line either way
        result, lines = rebuild(project, capsys, 1, use_cache=use_cache)
        assert result.crashed == [] and result.cache_misses == 3
        assert (project["out"] / "report" / "ledger.json").is_file()
        assert "cache folder" in lines[0] and "is not a folder: nothing is cached" in lines[0]


def test_no_cache_still_checks_nothing_and_overwrites(built, capsys):
    project, before, keys = built
    path = project["out"] / "cache" / f"{keys['ch7/a']}.json"
    path.write_text("{broken")
    result, _ = rebuild(project, capsys, 0, use_cache=False)  # not read: no warning
    assert result.cache_hits == 0
    assert json.loads(path.read_text())["key"] == keys["ch7/a"]
    assert tree(project["out"] / "report") == before


def test_oversized_entry_is_absent(built, capsys, monkeypatch):
    project, before, keys = built
    cache = project["out"] / "cache"
    size = (cache / f"{keys['ch7/a']}.json").stat().st_size
    monkeypatch.setattr(cache_mod, "MAX_ENTRY_BYTES", size - 1)
    # a's entry is too large to read and to store, and so is every entry at least as large
    # (the quick checks' result is): one warning each
    larger = sorted(p.stem for p in cache.glob("*.json") if p.stat().st_size >= size)
    result, lines = rebuild(project, capsys, len(larger))
    assert keys["ch7/a"] in larger
    for key, line in zip(larger, sorted(lines), strict=True):
        assert key in line and f"larger than {size - 1} bytes" in line
    assert tree(project["out"] / "report") == before


# --- the pieces -------------------------------------------------------------------------------

def test_entry_format_is_part_of_the_key(monkeypatch):
    k2 = cache_mod.study_key("ch7/a", {}, "src", {"python": "3"})
    monkeypatch.setattr(cache_mod, "FORMAT", 1)
    assert cache_mod.study_key("ch7/a", {}, "src", {"python": "3"}) != k2


def test_store_then_load_round_trip_and_checks(tmp_path):
    warn = Warnings(emit=lambda line: None)
    c = Cache(tmp_path / "c", warn=warn)
    c.store("k1", {"x": [1.5, "inf", None]})
    assert c.load("k1") == {"x": [1.5, "inf", None]}
    assert c.load("k2") is None and warn.messages == []  # absent: silent
    assert c.load("k1", check=lambda p: "no") is None
    assert warn.messages == [f"cache entry {tmp_path / 'c' / 'k1.json'} has an invalid payload "
                             "(no): ignored, recomputed"]
    assert (c.hits, c.misses, c.rejected) == (1, 2, 1)


def test_read_regular_file(tmp_path):
    f = tmp_path / "f"
    f.write_bytes(b"abc")
    assert read_regular_file(f, 3) == b"abc"
    with pytest.raises(SpecialFileError, match="larger than 2 bytes"):
        read_regular_file(f, 2)
    with pytest.raises(FileNotFoundError):
        read_regular_file(tmp_path / "absent", 10)
    os.mkfifo(tmp_path / "fifo")
    with pytest.raises(SpecialFileError, match="a FIFO"):
        _in_thread(lambda: read_regular_file(tmp_path / "fifo", 10))
    (tmp_path / "null").symlink_to("/dev/null")
    with pytest.raises(SpecialFileError, match="a symlink"):
        read_regular_file(tmp_path / "null", 10)
    with pytest.raises(SpecialFileError, match="a device"):
        read_regular_file("/dev/null", 10)
    with pytest.raises(SpecialFileError, match="a directory"):
        read_regular_file(tmp_path, 10)


def test_svg_problem():
    assert pipeline.svg_problem('<?xml version="1.0"?>\n<svg x="1">\n</svg>\n') is None
    assert pipeline.svg_problem("") == "not SVG"
    assert pipeline.svg_problem({"svg": 1}) == "a dict, not text"


def test_every_real_study_shape_passes(project):
    """The shape check accepts what StudyOutput produces (all five parts used)."""
    out = StudyOutput()
    out.value("v", [1.0, 2.0], corrected=3, settings={"h": {"value": 1, "reason": "r"}},
              downstream=True, note="n")
    out.table("T", "t", ["a"], [[{"claim": "v"}, {"value": 1.0}, "x", 2]], notes="n")
    out.figure("F", "f", [{"title": "p", "series": []}])
    out.artifact("Table 7.1", "rule-table", "why")
    out.section("S", "<p>x</p>")
    payload = json.loads(canonical_json(out.to_dict()))
    assert pipeline.payload_problem(payload) is None


def _reports_imports(path: Path) -> set[str]:
    """The ``reports`` modules ``path`` imports (any depth in the file, also inside functions)."""
    import ast

    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module == "reports":
                found.update(f"reports.{a.name}" for a in node.names)
            elif node.module.startswith("reports."):
                found.add(node.module)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("reports."))
    return found


def test_every_reports_module_a_study_runs_enters_the_study_key():
    """A study's result depends on the code it runs: every ``reports`` module that the studies
    import, directly or through another, is one of :func:`reports.cache.source_files` (else an
    edit to it would leave stale results in the cache)."""
    root = cache_mod.ROOT
    keyed = {p.relative_to(root).with_suffix("").as_posix().replace("/", ".")
             for p in cache_mod.source_files(root) if p.suffix == ".py"}
    todo = [p for p in (root / "reports" / "studies").glob("*.py")]
    seen: set[str] = set()
    while todo:
        for name in _reports_imports(todo.pop()):
            if name in seen or name == "reports.studies":
                continue
            seen.add(name)
            file = root / (name.replace(".", "/") + ".py")
            if file.is_file():
                todo.append(file)
    assert seen, "no reports import found: the scan is broken"
    assert sorted(seen - keyed) == []


def test_thesis_input_tables_enter_the_study_key():
    names = {p.relative_to(cache_mod.ROOT).as_posix()
             for p in cache_mod.source_files(cache_mod.ROOT)}
    assert "derive/data/inputs.toml" in names
