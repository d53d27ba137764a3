"""Where a build writes and what happens when it cannot (issue 10, items 7 and 9).

- generated code goes to ``<build folder>/gen`` (also from the worker processes of ``--jobs``),
  the cache to ``<build folder>/cache``, unless ``$PIDKIT_GEN_DIR`` says otherwise;
- output problems are exit 2 with one line ``cannot write the report to X: <reason>`` and the
  previous report stays whole (we run as root, for whom a read-only folder is writable, so
  "permission denied" and "no space" are injected at the write);
- the build lock holds while its file (if any) is deleted; the report folder is ``0755`` under
  the umask ``022``.

Fake studies in tmp_path, as in tests/test_pipeline.py.
"""

from __future__ import annotations

import errno
import fcntl
import functools
import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest
import sympy

from derive import codegen
from derive.errors import InputError
from reports import catalogue, cli, pipeline, render
from reports.study import StudyOutput, StudySpec

REPO = Path(__file__).resolve().parents[1]
CATALOGUE = catalogue.parse(
    "kind\tid\tchapter\tclass\tcaption\nTable\t7.1\t7\tcomputed\tIndices\n", "test-catalogue")
CLAIMS = """
[defaults]
tolerance = {rel = 1e-3}

[[claim]]
id = "o/a"
artifact = "Table 7.1"
printed = 7.0

[[claim]]
id = "o/b"
artifact = "Table 7.1"
printed = 5.0
"""
X, Y = sympy.symbols("x y")
CALLS: list[str] = []


def study_a(settings):
    CALLS.append("a")
    f = codegen.generate("outtest_a", {"r": X * Y + 1}, [X, Y])
    out = StudyOutput()
    out.value("o/a", float(f(2.0, 3.0)["r"]), note=f.source_path)
    out.artifact("Table 7.1", "regenerated")
    return out


def study_b(settings):
    CALLS.append("b")
    f = codegen.generate("outtest_b", {"r": X + Y}, [X, Y])
    out = StudyOutput()
    out.value("o/b", float(f(2.0, 3.0)["r"]), note=f.source_path)
    return out


@pytest.fixture
def project(tmp_path, monkeypatch, project_dirs):
    monkeypatch.delenv("PIDKIT_GEN_DIR", raising=False)
    claims, root = project_dirs(tmp_path, {"ch7.toml": CLAIMS})
    reg = {"ch7": [StudySpec("ch7", "a", "7.1 A", study_a, {}, __name__),
                   StudySpec("ch7", "b", "7.2 B", study_b, {}, __name__)]}
    CALLS.clear()
    codegen.clear_memory_cache()
    yield {"registry": reg, "claims_dir": claims, "catalogue": CATALOGUE, "root": root,
           "out": tmp_path / "out"}
    codegen.clear_memory_cache()


def tree(path: Path) -> dict[str, bytes]:
    return {p.relative_to(path).as_posix(): p.read_bytes()
            for p in sorted(path.rglob("*")) if p.is_file()}


def notes(out: Path) -> dict[str, str]:
    doc = json.loads((out / "report" / "ledger.json").read_text(encoding="utf-8"))
    return {c["id"]: c["note"] for c in doc["claims"]}


def leftovers(out: Path) -> list[str]:
    return sorted(p.name for p in out.iterdir() if p.name.startswith(".report-"))


# --- item 7: generated code and caches under the build folder ---------------------------------

@pytest.mark.parametrize("jobs, start", [(1, None), (2, None), (2, "spawn")])
def test_generated_code_and_cache_go_under_the_build_folder(project, jobs, start, monkeypatch):
    """Also in worker processes that do not inherit the parent's memory (``spawn``, as
    Python 3.14's default ``forkserver``): the folder reaches them through the environment."""
    import multiprocessing

    if start is not None:
        monkeypatch.setattr(pipeline.cf, "ProcessPoolExecutor", functools.partial(
            pipeline.cf.ProcessPoolExecutor, mp_context=multiprocessing.get_context(start)))
    out = project["out"]
    result = pipeline.build(jobs=jobs, **project)
    assert result.crashed == []
    paths = {cid: Path(p) for cid, p in notes(out).items()}
    assert set(paths) == {"o/a", "o/b"}
    for p in paths.values():  # also from the worker processes (jobs=2)
        assert p.parent == out / "gen" and p.is_file(), p
        assert not p.resolve().is_relative_to(REPO)
    assert sorted(q.name.split("-")[0] for q in (out / "gen").glob("*.py")) == [
        "outtest_a", "outtest_b"]
    # the two studies and the derivations' quick checks (reports/quick_checks.py)
    assert len(list((out / "cache").glob("*.json"))) == 3
    assert codegen.gen_dir() == codegen.default_gen_dir()  # the build's folder does not leak


def test_user_gen_dir_wins(project, monkeypatch, tmp_path):
    monkeypatch.setenv("PIDKIT_GEN_DIR", str(tmp_path / "mine"))
    pipeline.build(jobs=2, **project)
    assert {Path(p).parent for p in notes(project["out"]).values()} == {tmp_path / "mine"}
    assert not (project["out"] / "gen").exists()


def test_gen_dir_default_is_the_users_cache_folder(monkeypatch):
    import platformdirs

    monkeypatch.delenv("PIDKIT_GEN_DIR", raising=False)
    assert codegen.gen_dir() == Path(platformdirs.user_cache_dir("pidkit")) / "gen"


# --- item 9: output problems -------------------------------------------------------------------

@pytest.fixture
def cli_build(project, monkeypatch):
    """``pidkit build`` through cli.main on the fake project (``--out`` from the command line)."""
    args = {k: v for k, v in project.items() if k != "out"}
    monkeypatch.setattr(pipeline, "build", functools.partial(pipeline.build, **args))

    def run(capsys, *argv):
        code = cli.main(["build", *argv])
        out, err = capsys.readouterr()
        return code, out, err

    return run


def one_line(err: str) -> str:
    assert err.endswith("\n") and err.count("\n") == 1, repr(err)
    return err.strip()


def test_out_empty_is_exit_2(cli_build, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = cli_build(capsys, "--out", "")
    assert code == 2 and out == ""
    assert one_line(err) == ("pidkit: error: cannot write the report to '': the folder name "
                             "is empty")
    assert list(tmp_path.glob("report")) == [] and CALLS == []


def test_out_naming_a_file_is_exit_2(cli_build, capsys, tmp_path):
    f = tmp_path / "notes.txt"
    f.write_text("keep me")
    code, out, err = cli_build(capsys, "--out", str(f))
    assert code == 2 and out == ""
    assert one_line(err) == f"pidkit: error: cannot write the report to {f}: not a directory"
    code, _, err = cli_build(capsys, "--out", str(f / "sub"))
    assert code == 2
    assert one_line(err) == (f"pidkit: error: cannot write the report to {f / 'sub'}: "
                             "not a directory")
    assert f.read_text() == "keep me" and CALLS == []


@pytest.mark.parametrize("error, reason", [
    (PermissionError(errno.EACCES, "Permission denied"), "permission denied"),
    (OSError(errno.ENOSPC, "No space left on device"), "no space left on device"),
    (OSError(errno.EROFS, "Read-only file system"), "read-only file system"),
])
def test_write_failure_keeps_the_old_report(cli_build, capsys, project, monkeypatch,
                                            error, reason):
    out = project["out"]
    code, _, _ = cli_build(capsys, "--out", str(out))
    assert code == 0
    before = tree(out / "report")
    real = render.write_text
    seen = []

    def failing(path, text):
        seen.append(path)
        if len(seen) == 3:  # part of the new report is already written
            raise type(error)(error.errno, error.strerror, str(path))
        real(path, text)

    monkeypatch.setattr(render, "write_text", failing)
    code, stdout, err = cli_build(capsys, "--out", str(out), "--no-cache")
    assert code == 2 and stdout == ""
    err = "".join(ln for ln in err.splitlines(True)  # the studies' progress lines go first
                  if not ln.startswith("pidkit build: "))
    assert one_line(err) == f"pidkit: error: cannot write the report to {out}: {reason}"
    assert tree(out / "report") == before and leftovers(out) == []
    monkeypatch.setattr(render, "write_text", real)
    code, _, _ = cli_build(capsys, "--out", str(out))  # the lock was released
    assert code == 0 and tree(out / "report") == before


def test_full_disk_without_a_file_name(project, monkeypatch):
    """``write`` on a full disk raises ENOSPC without a file name: still the output's fault."""
    pipeline.build(**project)
    before = tree(project["out"] / "report")

    def full(path, text):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(render, "write_text", full)
    with pytest.raises(InputError, match=r": no space left on device$"):
        pipeline.build(use_cache=False, **project)  # with work to do (not an identical rebuild)
    assert tree(project["out"] / "report") == before


def test_unwritable_folder_fails_before_the_studies(project, monkeypatch):
    def refuse(build):
        raise PermissionError(errno.EACCES, "Permission denied", str(build / ".report-tmp-x"))

    monkeypatch.setattr(pipeline, "report_tmp", refuse)
    with pytest.raises(InputError, match="permission denied"):
        pipeline.build(**project)
    assert CALLS == []  # no study ran


def test_failed_second_rename_puts_the_old_report_back(project, monkeypatch):
    pipeline.build(**project)
    out = project["out"]
    before = tree(out / "report")
    real = os.rename

    def rename(src, dst):
        if Path(src).name.startswith(pipeline.TMP_PREFIX):
            raise PermissionError(errno.EACCES, "Permission denied", src, None, dst)
        real(src, dst)

    monkeypatch.setattr(pipeline.os, "rename", rename)
    with pytest.raises(InputError, match=f"cannot write the report to {out}: permission denied"):
        pipeline.build(use_cache=False, **project)  # with work to do
    assert tree(out / "report") == before and leftovers(out) == []


def test_output_error_passes_other_errors_through(tmp_path):
    build = tmp_path / "b"
    err = pipeline.output_error(build, PermissionError(errno.EACCES, "Permission denied",
                                                       str(build / "report" / "x")))
    assert str(err) == f"cannot write the report to {build}: permission denied"
    assert pipeline.output_error(build, PermissionError(
        errno.EACCES, "Permission denied", str(tmp_path / "templates" / "page.html"))) is None
    assert pipeline.output_error(build, OSError(errno.EBADF, "Bad file descriptor")) is None
    parent = pipeline.output_error(build, OSError(errno.ENOTDIR, "Not a directory",
                                                  str(tmp_path)))
    assert str(parent).endswith(": not a directory")


# --- permissions and the lock ------------------------------------------------------------------

@pytest.mark.parametrize("umask, mode", [(0o022, 0o755), (0o027, 0o750)])
def test_report_folder_has_the_usual_permissions(project, umask, mode):
    old = os.umask(umask)
    try:
        pipeline.build(**project)
        pipeline.build(**project)  # also when it replaces a previous report
    finally:
        os.umask(old)
    report = project["out"] / "report"
    assert stat.S_IMODE(report.stat().st_mode) == mode
    assert stat.S_IMODE((report / "index.html").stat().st_mode) == mode & 0o666


def _delete_lock_files(build: Path) -> None:
    for p in build.glob(".*lock*"):
        p.unlink()


def test_lock_excludes_a_second_build_even_when_its_file_is_deleted(tmp_path):
    build = tmp_path / "b"
    build.mkdir()
    (build / ".build.lock").write_text("")  # left by an older pidkit: irrelevant now
    with pipeline._Lock(build):
        _delete_lock_files(build)
        with pytest.raises(InputError, match=f"another pidkit build is running in {build}"):
            with pipeline._Lock(build):
                pass
    with pipeline._Lock(build):  # released
        pass


HOLD = """
import sys
from pathlib import Path
from reports.pipeline import _Lock
with _Lock(Path(sys.argv[1])):
    print("held", flush=True)
    sys.stdin.readline()
"""


def test_lock_held_by_another_process(project):
    out = project["out"]
    out.mkdir()
    child = subprocess.Popen([sys.executable, "-c", HOLD, str(out)], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True, cwd=REPO)
    try:
        assert child.stdout.readline().strip() == "held"
        _delete_lock_files(out)
        with pytest.raises(InputError, match="another pidkit build is running"):
            pipeline.build(**project)
        assert CALLS == [] and not (out / "report").exists()
    finally:
        child.stdin.write("\n")
        child.stdin.close()
        child.wait(60)
    assert child.returncode == 0
    assert pipeline.build(**project).crashed == []


def test_lock_file_fallback_where_folders_cannot_be_locked(tmp_path, monkeypatch):
    """Some network file systems refuse flock on a folder: then ``.build.lock`` is locked."""
    real = fcntl.flock

    def flock(fd, op):
        if stat.S_ISDIR(os.fstat(fd).st_mode):
            raise OSError(errno.ENOLCK, "No locks available")
        return real(fd, op)

    monkeypatch.setattr(pipeline.fcntl, "flock", flock)
    build = tmp_path / "b"
    build.mkdir()
    with pipeline._Lock(build):
        assert (build / ".build.lock").is_file()
        with pytest.raises(InputError, match="another pidkit build is running"):
            with pipeline._Lock(build):
                pass
    with pipeline._Lock(build):
        pass
