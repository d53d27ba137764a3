"""derive/codegen.py: CSE'd generated module on disk, keyed by content hash, reused, repaired."""

import hashlib
import re
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy

from derive import codegen
from derive.errors import InputError

x, y, z = sympy.symbols("x y z")
EXPRS = {
    "u": sympy.sin(x * y) ** 2 + sympy.cos(x * y) * z,
    "v": (x * y + 1) / (z**2 + 1),
    "w": sympy.Integer(2),
}


@pytest.fixture
def gen_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("PIDKIT_GEN_DIR", str(tmp_path / "gen"))
    codegen.clear_memory_cache()
    yield tmp_path / "gen"
    codegen.clear_memory_cache()


def _expected(xv, yv, zv):
    return {
        k: np.broadcast_to(
            np.asarray(sympy.lambdify((x, y, z), e, "numpy")(xv, yv, zv), dtype=float),
            np.broadcast_shapes(np.shape(xv), np.shape(yv), np.shape(zv)),
        )
        for k, e in EXPRS.items()
    }


def test_file_written_with_cse_and_docstring(gen_dir):
    f = codegen.generate("demo", EXPRS, [x, y, z], doc="Demo formulas for the test.")
    files = list(gen_dir.glob("demo-*.py"))
    assert len(files) == 1 and str(files[0]) == f.source_path
    text = files[0].read_text()
    digest = re.fullmatch(r"demo-([0-9a-f]{16})\.py", files[0].name).group(1)
    assert hashlib.sha256(text.encode()).hexdigest()[:16] == digest
    code = text.split("_zero = numpy.zeros", 1)[1]  # the statements after the docstrings
    assert "_cse0 = x*y" in code  # one CSE pass: x*y is computed once
    assert code.count("x*y") == 1
    assert "Demo formulas for the test." in text
    assert "Demo formulas for the test." in f.__doc__
    out = f(0.3, 2.0, -1.5)
    exp = _expected(0.3, 2.0, -1.5)
    for k in EXPRS:
        np.testing.assert_allclose(out[k], exp[k], rtol=1e-14)


def test_reused_on_second_call(gen_dir):
    f1 = codegen.generate("demo", EXPRS, [x, y, z])
    path = f1.source_path
    mtime = (gen_dir / path.split("/")[-1]).stat().st_mtime_ns
    f2 = codegen.generate("demo", EXPRS, [x, y, z])
    assert f2.source_path == path
    assert f2 is f1  # cached in memory by hash
    assert (gen_dir / path.split("/")[-1]).stat().st_mtime_ns == mtime
    codegen.clear_memory_cache()
    f3 = codegen.generate("demo", EXPRS, [x, y, z])  # from the existing file
    assert f3.source_path == path and len(list(gen_dir.glob("demo-*.py"))) == 1


def test_corrupt_file_is_rewritten(gen_dir):
    f = codegen.generate("demo", EXPRS, [x, y, z])
    good = open(f.source_path).read()
    with open(f.source_path, "w") as fh:  # corrupt: wrong numbers, hash no longer matches
        fh.write(good.replace("+ _zero", "+ 1000.0 + _zero"))
    codegen.clear_memory_cache()
    g = codegen.generate("demo", EXPRS, [x, y, z])
    assert open(g.source_path).read() == good
    out = g(1.0, 2.0, 3.0)
    exp = _expected(1.0, 2.0, 3.0)
    for k in EXPRS:
        np.testing.assert_allclose(out[k], exp[k], rtol=1e-14)


def test_truncated_file_is_rewritten(gen_dir):
    f = codegen.generate("demo", EXPRS, [x, y, z])
    good = open(f.source_path).read()
    open(f.source_path, "w").close()
    codegen.generate("demo", EXPRS, [x, y, z])  # even with the function cached in memory
    assert open(f.source_path).read() == good


def test_broadcasting(gen_dir):
    f = codegen.generate("demo", EXPRS, [x, y, z])
    xv = np.linspace(-1, 1, 3).reshape(3, 1)
    yv = np.linspace(0.5, 2, 4)
    out = f(xv, yv, 0.7)
    exp = _expected(xv, yv, 0.7)
    for k in EXPRS:
        assert out[k].shape == (3, 4)  # also the constant output "w"
        np.testing.assert_allclose(out[k], exp[k], rtol=1e-14)


def test_awkward_argument_names(gen_dir):
    lam, lam2 = sympy.Symbol("lambda"), sympy.Symbol("a.b")
    f = codegen.generate("odd", {"r": lam * lam2 + 1}, [lam, lam2])
    assert float(f(2.0, 3.0)["r"]) == 7.0


def test_bad_input():
    with pytest.raises(ValueError, match="not arguments"):
        codegen.generate_source("bad", {"r": x + y}, [x])
    with pytest.raises(ValueError, match="identifier"):
        codegen.generate_source("not a name", {"r": x}, [x])


# --- where the generated modules go (issue 10, item 7) ----------------------------------------

def test_folder_precedence(tmp_path, monkeypatch):
    """$PIDKIT_GEN_DIR, else the caller's folder (the build's), else the user's cache folder;
    never the installation (which the user may not be able to write)."""
    import platformdirs

    monkeypatch.delenv("PIDKIT_GEN_DIR", raising=False)
    default = Path(platformdirs.user_cache_dir("pidkit")) / "gen"
    assert codegen.gen_dir() == codegen.default_gen_dir() == default
    repo = Path(codegen.__file__).resolve().parents[1]
    assert not default.resolve().is_relative_to(repo)
    with codegen.use_gen_dir(tmp_path / "a") as used:
        assert used == codegen.gen_dir() == tmp_path / "a"
        with codegen.use_gen_dir(tmp_path / "b"):
            assert codegen.gen_dir() == tmp_path / "b"
        assert codegen.gen_dir() == tmp_path / "a"
        monkeypatch.setenv("PIDKIT_GEN_DIR", str(tmp_path / "env"))
        assert codegen.gen_dir() == tmp_path / "env"  # the user's choice wins
        monkeypatch.setenv("PIDKIT_GEN_DIR", "")  # empty: unset
        assert codegen.gen_dir() == tmp_path / "a"
    assert codegen.gen_dir() == default


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="XDG_CACHE_HOME is Linux's")
def test_default_follows_the_platform_cache_folder(tmp_path, monkeypatch):
    monkeypatch.delenv("PIDKIT_GEN_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    codegen.clear_memory_cache()
    f = codegen.generate("demo", EXPRS, [x, y, z])
    assert Path(f.source_path).parent == tmp_path / "xdg" / "pidkit" / "gen"
    codegen.clear_memory_cache()


def test_unwritable_folder_is_one_input_error(tmp_path, monkeypatch):
    """A folder that cannot be made (under a regular file: refused even to root) is a one-line
    InputError naming it and the fix, not a traceback."""
    (tmp_path / "file").write_text("x")
    monkeypatch.setenv("PIDKIT_GEN_DIR", str(tmp_path / "file" / "gen"))
    codegen.clear_memory_cache()
    with pytest.raises(InputError) as info:
        codegen.generate("demo", EXPRS, [x, y, z])
    msg = str(info.value)
    assert msg == (f"cannot write generated code to {tmp_path / 'file' / 'gen'}: not a directory "
                   "(set PIDKIT_GEN_DIR to a writable folder)")
    codegen.clear_memory_cache()


def test_permission_denied_is_one_input_error(gen_dir, monkeypatch):
    def refuse(path, text):
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(codegen, "_write_atomic", refuse)
    with pytest.raises(InputError, match=r"cannot write generated code to .*: permission denied"):
        codegen.generate("demo", EXPRS, [x, y, z])


def test_existing_module_is_used_without_writing(gen_dir, monkeypatch):
    """A folder holding the right module needs no write (a shared read-only folder works)."""
    f = codegen.generate("demo", EXPRS, [x, y, z])
    codegen.clear_memory_cache()
    monkeypatch.setattr(codegen, "_write_atomic", lambda p, t: pytest.fail("wrote"))
    assert codegen.generate("demo", EXPRS, [x, y, z]).source_path == f.source_path


@pytest.mark.parametrize("kind", ["fifo", "directory", "symlink"])
def test_special_file_in_place_of_a_module(gen_dir, kind):
    """A FIFO (would block a plain read) or a symlink is never read: regenerated in its place;
    a folder cannot be replaced: a clear InputError."""
    import os
    import threading

    f = codegen.generate("demo", EXPRS, [x, y, z])
    path = Path(f.source_path)
    good = path.read_text()
    path.unlink()
    codegen.clear_memory_cache()
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "directory":
        path.mkdir()
    else:
        (gen_dir / "elsewhere.py").write_text(good)
        path.symlink_to(gen_dir / "elsewhere.py")
    box = {}

    def target():
        try:
            box["f"] = codegen.generate("demo", EXPRS, [x, y, z])
        except Exception as exc:  # noqa: BLE001 - inspected below
            box["error"] = exc

    th = threading.Thread(target=target, daemon=True)
    th.start()
    th.join(20.0)
    assert not th.is_alive(), "blocked"
    if kind == "directory":
        assert isinstance(box["error"], InputError) and "is a directory" in str(box["error"])
    else:
        assert path.is_file() and not path.is_symlink() and path.read_text() == good
        assert float(box["f"](1.0, 2.0, 3.0)["w"]) == 2.0
