"""PyDy-style code generation: SymPy formulas -> a generated, imported NumPy module.

Modelled on PyDy's codegen (one common-subexpression pass over all outputs, array arguments, a
generated docstring listing the formulas).  We write our own small generator instead of using
``lambdify`` directly because the generated source must live on disk (keyed by the SHA-256 of its
content) so that what runs is exactly what a reader can open, and a corrupt or stale file is
detected by its name/content hash mismatch and regenerated.

- :func:`generate` ``(name, exprs, args, doc="", backend="numpy", cse=True, arg_docs=None)
  -> f``; ``f(*arrays) -> {output: ndarray}`` broadcasts over its (numpy) arguments, which may
  also be passed by name (``f(x=..., y=...)``: the names of ``args``, made identifiers); a
  SymPy matrix output is one array (``broadcast + (rows, cols)``); ``arg_docs`` documents each
  argument in the generated docstring; with
  ``backend="math"`` ``f(*floats) -> {output: float}`` is scalar ``math``-module code (the
  per-step right-hand sides of the nonlinear simulators).  This is the one place a SymPy formula
  becomes a numeric function (``tests/test_layering.py``: no ``lambdify`` elsewhere).
- Folder (:func:`gen_dir`), first that applies: ``$PIDKIT_GEN_DIR``; the folder a caller set
  with :func:`use_gen_dir` (``pidkit build`` sets ``<build folder>/gen`` for itself and its
  worker processes); else the user's cache folder, ``platformdirs.user_cache_dir("pidkit")/gen``
  (``~/.cache/pidkit/gen`` on Linux).  Never the installation, which the user may not be able to
  write.  The default is the one import outside SymPy and the standard library in ``derive/``
  (``platformdirs``, imported only when no folder is given).
- Files ``<name>-<sha256(source)[:16]>.py``, written through a temporary file and
  :func:`os.replace`; only a regular file is read (:func:`read_regular_file`: a FIFO, device or
  symlink in its place is never opened or followed, but treated as corrupt and replaced).  A
  folder that cannot be written (or a folder in the file's place) gives one
  :class:`~derive.errors.InputError` line naming it.
- Loaded functions are cached in memory by (folder, hash); the expensive source construction
  (CSE + printing) is cached by the inputs.
- :func:`generate_cached` ``(name, key, build) -> (f, meta)`` loads a generated function
  *without importing SymPy* when it was generated before: a manifest
  ``<name>-<sha256(key)[:16]>.json`` beside the module records the module's content hash and
  the caller's JSON ``meta`` (e.g. which powers of s a matching fixes, the LaTeX of the
  formulas).  The key is the caller's inputs plus :func:`derivation_digest` -- the source text
  of every module of ``derive/``, SymPy's release file and the Python version, the only things a
  derivation in ``derive/`` can depend on -- so any edit of a derivation, of this generator or an
  upgrade of SymPy misses the manifest and runs ``build()`` (SymPy) again.  A missing, corrupt
  or foreign manifest, or a module whose content no longer matches the recorded hash, is a miss
  too: the function is derived and generated again and the manifest rewritten.

SymPy itself is imported on first use (:class:`derive._lazy.LazyModule`), so loading generated
code from disk costs only numpy and the generated module.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import importlib.util
import json
import keyword
import os
import re
import stat
import sys
import tempfile
import textwrap
import types
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from derive._lazy import LazyModule
from derive.errors import InputError

sympy = LazyModule("sympy", globals())

__all__ = ["generate", "generate_source", "generate_cached", "derivation_digest", "gen_dir",
           "default_gen_dir", "use_gen_dir", "source_path", "clear_memory_cache",
           "read_regular_file", "SpecialFileError", "MANIFEST_FORMAT"]

ENV = "PIDKIT_GEN_DIR"
_SOURCE_CACHE: dict[tuple, tuple[str, str]] = {}
_LOADED: dict[tuple[str, str], Callable] = {}
_CALLER_DIR: list[Path] = []  # a stack: use_gen_dir() nests


def default_gen_dir() -> Path:
    """``platformdirs.user_cache_dir("pidkit")/gen``: the folder when nothing else is set."""
    import platformdirs

    return Path(platformdirs.user_cache_dir("pidkit")) / "gen"


def gen_dir() -> Path:
    """The folder for generated modules: ``$PIDKIT_GEN_DIR``, else the innermost
    :func:`use_gen_dir` folder, else :func:`default_gen_dir`."""
    env = os.environ.get(ENV)
    if env:
        return Path(env)
    return _CALLER_DIR[-1] if _CALLER_DIR else default_gen_dir()


@contextlib.contextmanager
def use_gen_dir(folder: str | Path) -> Iterator[Path]:
    """Within the block, generated modules go to ``folder`` unless ``$PIDKIT_GEN_DIR`` is set
    (the user's choice wins).  Yields the folder :func:`gen_dir` then returns.

    Parameters
    ----------
    folder : str or path-like
        The folder for generated modules within the block (blocks nest).

    Examples
    --------
    >>> import os, tempfile
    >>> with tempfile.TemporaryDirectory() as d, use_gen_dir(d) as folder:
    ...     folder == Path(d) or ENV in os.environ
    True
    """
    _CALLER_DIR.append(Path(folder))
    try:
        yield gen_dir()
    finally:
        _CALLER_DIR.pop()


def clear_memory_cache() -> None:
    """Forget generated sources, loaded functions and manifests (the files on disk stay)."""
    _SOURCE_CACHE.clear()
    _LOADED.clear()
    _MANIFESTS.clear()
    _DIGEST.clear()


def _identifier(name: str, taken: set[str]) -> str:
    ident = re.sub(r"\W", "_", name) or "arg"
    if ident[0].isdigit() or ident.startswith("_cse"):
        ident = "a_" + ident
    if keyword.iskeyword(ident) or ident in {"numpy", "_shape", "_zero"}:
        ident += "_"
    base, k = ident, 1
    while ident in taken:
        ident = f"{base}_{k}"
        k += 1
    taken.add(ident)
    return ident


def _check_name(name: str) -> None:
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name) or keyword.iskeyword(name):
        raise ValueError(f"generated function name must be a Python identifier: {name!r}")


BACKENDS = ("numpy", "math")


def generate_source(
    name: str, exprs: Mapping[str, sympy.Expr], args: Sequence[sympy.Symbol], doc: str = "",
    backend: str = "numpy", cse: bool = True, arg_docs: Mapping[str, str] | None = None,
) -> str:
    """The Python source of the generated module (one CSE pass over all outputs).

    An output may be a SymPy matrix: its entries join the one CSE pass, and it is returned as
    an array of shape ``broadcast + (rows, cols)`` (numpy backend) or a list of row lists of
    floats (math backend).  ``arg_docs`` maps argument names to a description: the generated
    docstring then documents each argument (a numpydoc ``Parameters`` section).

    ``backend="numpy"``: the arguments are arrays broadcast together and every output is a
    float array of the broadcast shape.  ``backend="math"``: scalar code on Python floats with
    the ``math`` module (no numpy call per operation: for right-hand sides evaluated once per
    integration step, where numpy's per-call overhead dominates).  Its CSE temporaries are
    named ``x0, x1, ...`` as :func:`sympy.lambdify` names them, so the terms print in the same
    order and the code does the same floating-point operations as ``lambdify(..., cse=True)``.
    ``cse=False`` prints each output as it is (no common-subexpression pass: the operations of
    a plain ``lambdify``).

    Parameters
    ----------
    name, exprs, args, doc, backend, cse, arg_docs
        As :func:`generate` (every free symbol of ``exprs`` must be one of ``args``; ``doc``
        defaults to ``Generated function <name>.``).

    Returns
    -------
    str
        The module's source.

    Raises
    ------
    ValueError
        On a bad name or backend, a formula symbol that is not an argument, or an ``arg_docs``
        entry that names no argument.

    Examples
    --------
    >>> x, y = sympy.symbols("x y")
    >>> source = generate_source("area", {"a": x * y, "b": x * y + 1}, [x, y], backend="math")
    >>> print(source[source.index("def area"):].replace(chr(10) + chr(10), chr(10)))
    def area(x, y):
    ...
        x0 = x*y
        return {
            'a': float(x0),
            'b': float(x0 + 1),
        }
    """
    _check_name(name)
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, not {backend!r}")
    taken: set[str] = set()
    safe = {a: sympy.Symbol(_identifier(a.name, taken)) for a in args}
    keys = list(exprs)
    shapes: dict[str, tuple[int, int] | None] = {}
    values = []
    for k in keys:
        v = exprs[k]
        if isinstance(v, sympy.MatrixBase):
            shapes[k] = tuple(v.shape)
            values += [sympy.sympify(e).xreplace(safe) for e in v]  # row-major
        else:
            shapes[k] = None
            values.append(sympy.sympify(v).xreplace(safe))
    free = set().union(*(v.free_symbols for v in values)) if values else set()
    missing = free - set(safe.values())
    if missing:
        names = sorted(map(str, missing))
        raise ValueError(f"formulas use symbols that are not arguments: {names}")
    cse_names = sympy.numbered_symbols("_cse" if backend == "numpy" else "x",
                                       exclude=set(safe.values()))
    replacements, reduced = (sympy.cse(values, symbols=cse_names) if cse else ([], values))
    if backend == "numpy":
        from sympy.printing.numpy import NumPyPrinter

        printer = NumPyPrinter({"fully_qualified_modules": True, "inline": True})
        kinds = ("numpy arrays, broadcast together", "float arrays", "array_like")
    else:
        from sympy.printing.pycode import PythonCodePrinter

        printer = PythonCodePrinter({"fully_qualified_modules": True, "inline": True})
        kinds = ("floats", "floats", "float")
    argnames = [safe[a].name for a in args]
    lines = []
    header = doc.strip() or f"Generated function {name}."
    listing = "\n".join(f"    {k} = {sympy.sstr(exprs[k])}" for k in keys)
    params = ""
    if arg_docs:
        unknown = sorted(set(arg_docs) - {a.name for a in args})
        if unknown:
            raise ValueError(f"arg_docs names no argument: {unknown}")
        params = "Parameters\n----------\n" + "".join(
            f"{safe[a].name} : {kinds[2]}\n    {arg_docs.get(a.name, '')}\n"
            for a in args) + "\n"
    docstring = (
        f"{header}\n\nArguments ({kinds[0]}): {', '.join(argnames)}\n\n{params}"
        f"Returns a dict of {kinds[1]}:\n{listing}\n"
    ).replace('"""', "'''").replace("\\", "\\\\")
    lines.append('"""Generated by pidkit derive/codegen.py from SymPy formulas; do not edit.')
    lines.append("")
    lines.append(docstring.rstrip())
    lines.append('"""')
    lines.append("")
    lines.append("import numpy" if backend == "numpy" else "import math")
    lines.append("")
    lines.append("")
    lines.append(f"def {name}({', '.join(argnames)}):")
    lines.append(textwrap.indent(f'"""{docstring.rstrip()}\n"""', "    "))
    zero = ""
    if backend == "numpy":
        for a in argnames:
            lines.append(f"    {a} = numpy.asarray({a}, dtype=float)")
        arg_shapes = ", ".join(f"numpy.shape({a})" for a in argnames)
        lines.append(f"    _zero = numpy.zeros(numpy.broadcast_shapes({arg_shapes}))")
        zero = " + _zero"
    for sym, sub in replacements:
        lines.append(f"    {sym.name} = {printer.doprint(sub)}")
    lines.append("    return {")
    entries = iter(reduced)
    for k in keys:
        shape = shapes[k]
        if shape is None:
            text = printer.doprint(next(entries))
            value = f"{text}{zero}" if zero else f"float({text})"
            lines.append(f"        {k!r}: {value},")
            continue
        rows, cols = shape
        cells = [[printer.doprint(next(entries)) for _ in range(cols)] for _ in range(rows)]
        if zero:
            flat = ", ".join(f"{c}{zero}" for row in cells for c in row)
            lines.append(f"        {k!r}: numpy.stack([{flat}], axis=-1).reshape("
                         f"_zero.shape + ({rows}, {cols})),")
        else:
            text = ", ".join("[" + ", ".join(f"float({c})" for c in row) + "]" for row in cells)
            lines.append(f"        {k!r}: [{text}],")
    lines.append("    }")
    return "\n".join(lines) + "\n"


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def source_path(name: str, source: str, folder: Path | None = None) -> Path:
    """Where :func:`generate` keeps the module with this source.

    Parameters
    ----------
    name : str
        The generated function's name (the file's prefix).
    source : str
        The module's source (:func:`generate_source`); its hash names the file.
    folder : path-like, optional
        The folder (default :func:`gen_dir`).

    Returns
    -------
    Path
        ``<folder>/<name>-<sha256(source)[:16]>.py``.

    Examples
    --------
    >>> path = source_path("area", "x = 1", Path("gen"))
    >>> path.stem == "area-" + hashlib.sha256(b"x = 1").hexdigest()[:16], path.parent.name
    (True, 'gen')
    """
    return (folder or gen_dir()) / f"{name}-{_digest(source)}.py"


def _write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}-", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


class SpecialFileError(OSError):
    """The path exists but is not a regular file we may read (``strerror`` says what it is)."""


_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISLNK, "a symlink"),
          (stat.S_ISCHR, "a device"), (stat.S_ISBLK, "a device"), (stat.S_ISSOCK, "a socket"))


def _kind(mode: int) -> str:
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def read_regular_file(path: str | Path, limit: int) -> bytes:
    """The bytes of ``path`` if it is a regular file (not a symlink) of at most ``limit`` bytes.

    Never blocks and never opens a device: the path is ``lstat``-ed first (a folder, FIFO,
    socket, device or symlink raises :class:`SpecialFileError` without being opened), then
    opened with ``O_NONBLOCK | O_NOFOLLOW`` and checked again on the descriptor (the same
    inode, still regular, size within ``limit``).  ``FileNotFoundError`` and other
    :class:`OSError` pass through.  (Shared with :mod:`reports.cache`.)

    Parameters
    ----------
    path : str or path-like
        The file to read.
    limit : int
        The largest size accepted, in bytes.

    Returns
    -------
    bytes

    Raises
    ------
    SpecialFileError
        When ``path`` is not a regular file, or is larger than ``limit``.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     file = Path(d) / "f.txt"
    ...     _ = file.write_bytes(b"abc")
    ...     print(read_regular_file(file, 10), end=" ")
    ...     try:
    ...         read_regular_file(d, 10)
    ...     except SpecialFileError as exc:
    ...         print(exc.strerror)
    b'abc' a directory
    """
    path = os.fspath(path)
    st = os.lstat(path)
    if not stat.S_ISREG(st.st_mode):
        raise SpecialFileError(errno.EINVAL, _kind(st.st_mode), path)
    if st.st_size > limit:
        raise SpecialFileError(errno.EFBIG, f"larger than {limit} bytes", path)
    flags = os.O_RDONLY | os.O_NONBLOCK | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        if exc.errno == errno.ELOOP:  # replaced by a symlink since the lstat
            raise SpecialFileError(errno.EINVAL, "a symlink", path) from None
        raise
    try:
        fst = os.fstat(fd)
        if not stat.S_ISREG(fst.st_mode) or (fst.st_dev, fst.st_ino) != (st.st_dev, st.st_ino):
            raise SpecialFileError(errno.EINVAL, "changing (replaced while being opened)", path)
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > limit:
            raise SpecialFileError(errno.EFBIG, f"larger than {limit} bytes", path)
        return b"".join(chunks)
    finally:
        os.close(fd)


#: Generated modules are a few kB; anything beyond this is not one of ours.
MAX_MODULE_BYTES = 16 << 20


def _read_ok(path: Path, digest: str) -> bytes | None:
    """The file's bytes if it is a regular file whose content hash matches ``digest``."""
    try:
        data = read_regular_file(path, MAX_MODULE_BYTES)
    except OSError:
        return None
    return data if hashlib.sha256(data).hexdigest()[:16] == digest else None


def _reason(exc: OSError) -> str:
    text = exc.strerror or str(exc) or type(exc).__name__
    return text[:1].lower() + text[1:]


def generate(
    name: str, exprs: Mapping[str, sympy.Expr], args: Sequence[sympy.Symbol], doc: str = "",
    backend: str = "numpy", cse: bool = True, arg_docs: Mapping[str, str] | None = None,
) -> Callable[..., dict]:
    """Generate, write, import and return ``f(*arrays) -> {output name: ndarray}``.

    ``exprs`` maps output names to SymPy expressions in the symbols ``args`` (the argument
    order of ``f``).  The module is ``<gen_dir>/<name>-<sha256[:16]>.py``; an existing file
    whose content hash matches its name is reused, a missing or corrupt one is (re)written.
    ``backend`` is ``"numpy"`` (arrays) or ``"math"`` (scalar floats), ``cse`` whether one
    common-subexpression pass runs, ``arg_docs`` the argument descriptions of the generated
    docstring; matrix outputs are arrays (see :func:`generate_source`).  Raises
    :class:`~derive.errors.InputError` when the folder cannot be written.

    Parameters
    ----------
    name : str
        The generated function's name (a Python identifier); also the module file's prefix.
    exprs : mapping of str to sympy.Expr or sympy.Matrix
        Output name -> formula (a scalar or a matrix).
    args : sequence of sympy.Symbol
        The arguments, in the generated function's order.
    doc : str, optional
        The first lines of the generated docstring.
    backend : {"numpy", "math"}, optional
        Broadcasting array code, or scalar code on floats.
    cse : bool, optional
        Whether one common-subexpression pass runs over all outputs.
    arg_docs : mapping of str to str, optional
        Argument name -> description, for the generated docstring's ``Parameters`` section.

    Returns
    -------
    callable
        ``f(*arrays) -> {output name: ndarray}`` (arguments by position or by name);
        ``f.source_path`` is the module file.

    Examples
    --------
    >>> import tempfile
    >>> s, k = sympy.symbols("s k")
    >>> with tempfile.TemporaryDirectory() as d, use_gen_dir(d):
    ...     f = generate("char", {"p": s**2 + k * s + 1, "M": sympy.Matrix([[s, k]])}, [s, k])
    ...     out = f([0.0, 1.0, 2.0], k=3.0)
    >>> out["p"].tolist(), out["M"].shape
    ([1.0, 5.0, 11.0], (3, 1, 2))
    """
    def frozen(v):
        return sympy.ImmutableMatrix(v) if isinstance(v, sympy.MatrixBase) else sympy.sympify(v)

    key = (name, tuple((k, frozen(v)) for k, v in exprs.items()), tuple(args), doc, backend,
           cse, tuple(sorted((arg_docs or {}).items())))
    cached = _SOURCE_CACHE.get(key)
    if cached is None:
        source = generate_source(name, exprs, args, doc, backend, cse, arg_docs)
        cached = (source, _digest(source))
        _SOURCE_CACHE[key] = cached
    source, digest = cached
    folder = gen_dir()
    path = folder / f"{name}-{digest}.py"
    data = _read_ok(path, digest)
    if data is None:
        try:
            _write_atomic(path, source)
        except OSError as exc:
            raise InputError(f"cannot write generated code to {folder}: {_reason(exc)} (set "
                             f"{ENV} to a writable folder)") from None
        data = source.encode("utf-8")
    return _load(name, folder, path, digest, data)


def _load(name: str, folder: Path, path: Path, digest: str, data: bytes) -> Callable[..., dict]:
    """The function ``name`` of the verified module bytes ``data`` (cached by folder, hash)."""
    loaded_key = (str(folder.resolve()), digest)
    fn = _LOADED.get(loaded_key)
    if fn is None:
        # Execute the verified bytes of the file itself (no bytecode cache, so the code that
        # runs is exactly the file on disk).
        modname = f"pidkit_gen_{name}_{digest}"
        module = types.ModuleType(modname)
        module.__file__ = str(path)
        exec(compile(data, str(path), "exec"), module.__dict__)
        fn = getattr(module, name)
        fn.source_path = str(path)
        _LOADED[loaded_key] = fn
    return fn


# ---------------------------------------------------------------------------------------------
# generated code loaded without SymPy: manifests

#: Manifest format, part of every manifest key.
MANIFEST_FORMAT = 1
#: A manifest holds a module hash and some LaTeX; anything beyond this is not one of ours.
MAX_MANIFEST_BYTES = 4 << 20
_MANIFESTS: dict[tuple[str, str], tuple[str, Any]] = {}
_DERIVE = Path(__file__).resolve().parent
_DIGEST: dict[str, str] = {}


def derivation_digest() -> str:
    """sha256 over what a derivation of ``derive/`` and its generated code can depend on: the
    text of every ``.py`` file under ``derive/`` (by relative path), SymPy's ``release.py``
    (its version; read, not imported) and the Python version.  Cached per process
    (:func:`clear_memory_cache` forgets it)."""
    folder = str(_DERIVE)
    if folder not in _DIGEST:
        _DIGEST[folder] = _derivation_digest()
    return _DIGEST[folder]


def _derivation_digest() -> str:
    h = hashlib.sha256()
    for p in sorted(_DERIVE.rglob("*.py"), key=lambda q: q.relative_to(_DERIVE).as_posix()):
        if "__pycache__" in p.parts:
            continue
        h.update(p.relative_to(_DERIVE).as_posix().encode("utf-8") + b"\0")
        h.update(hashlib.sha256(p.read_bytes()).hexdigest().encode("ascii") + b"\n")
    spec = importlib.util.find_spec("sympy")
    release = Path(spec.origin).parent / "release.py" if spec and spec.origin else None
    h.update(b"sympy\0" + (release.read_bytes() if release and release.is_file() else b"?"))
    h.update(("python\0" + ".".join(map(str, sys.version_info[:3]))).encode("ascii"))
    return h.hexdigest()


def _manifest_key(name: str, key: Mapping[str, Any]) -> dict:
    """The manifest's key as JSON values (what reading it back gives: tuples become lists)."""
    return json.loads(_canonical({"format": MANIFEST_FORMAT, "name": name, "key": dict(key),
                                  "derivation": derivation_digest()}))


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=False,
                      allow_nan=False)


def _read_manifest(path: Path, full_key: dict) -> tuple[str, Any] | None:
    """``(module digest, meta)`` of the manifest at ``path`` if it is ours and for ``full_key``."""
    try:
        entry = json.loads(read_regular_file(path, MAX_MANIFEST_BYTES).decode("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if not isinstance(entry, dict) or set(entry) != {"key", "digest", "meta"}:
        return None
    digest = entry["digest"]
    if entry["key"] != full_key or not (isinstance(digest, str)
                                        and re.fullmatch(r"[0-9a-f]{16}", digest)):
        return None
    return digest, entry["meta"]


def generate_cached(
    name: str, key: Mapping[str, Any],
    build: Callable[[], tuple], *, cse: bool = True,
) -> tuple[Callable[..., dict], Any]:
    """``(f, meta)``: the generated function ``name`` for the JSON ``key``, and ``meta``.

    ``build()`` derives it (SymPy) and returns ``(exprs, args, doc, meta)`` as for
    :func:`generate`, plus any JSON ``meta`` the caller needs besides the function, or
    ``(exprs, args, doc, meta, arg_docs)`` with the argument descriptions of the generated
    docstring (:func:`generate_source`).  When the
    manifest for (``name``, ``key``, :func:`derivation_digest`) exists and its module file is
    intact, neither ``build`` nor SymPy runs: the module is read, its hash checked, and it is
    executed.  Otherwise ``build()`` runs, :func:`generate` writes the module and the manifest
    is written (atomically).  ``meta`` is returned as its JSON round trip on both paths (dict
    order kept), so a hit and a miss give equal values.  ``key`` must hold every input of
    ``build`` (the derivation's source is in the digest).  ``cse=False``: no
    common-subexpression pass (as :func:`generate`; part of the manifest key).

    Parameters
    ----------
    name : str
        The generated function's name (a Python identifier).
    key : mapping of str to JSON value
        Every input of ``build`` (the manifest's key, with :func:`derivation_digest`).
    build : callable
        ``build() -> (exprs, args, doc, meta)`` or ``(exprs, args, doc, meta, arg_docs)``;
        runs only on a miss.
    cse : bool, optional
        Whether one common-subexpression pass runs (keyword only).

    Returns
    -------
    f : callable
        As :func:`generate` returns.
    meta : JSON value
        The ``meta`` of ``build``, as its JSON round trip.

    Examples
    --------
    >>> import tempfile
    >>> def build():
    ...     x = sympy.Symbol("x")
    ...     return {"y": 2 * x}, [x], "Twice x.", {"degree": 1}
    >>> with tempfile.TemporaryDirectory() as d, use_gen_dir(d):
    ...     f, meta = generate_cached("twice", {"order": 1}, build)
    ...     clear_memory_cache()
    ...     g, again = generate_cached("twice", {"order": 1}, lambda: 1 / 0)  # a hit: no build
    >>> float(g(4.0)["y"]), meta == again == {"degree": 1}
    (8.0, True)
    """
    _check_name(name)
    full_key = _manifest_key(name, key if cse else {**key, "cse": False})
    text = _canonical(full_key)
    tag = _digest(text)
    folder = gen_dir()
    path = folder / f"{name}-{tag}.json"
    found = _MANIFESTS.get((str(folder), text))
    if found is None:
        found = _read_manifest(path, full_key)
    if found is not None:
        digest, meta = found
        module = folder / f"{name}-{digest}.py"
        data = _read_ok(module, digest)
        if data is not None:
            _MANIFESTS[(str(folder), text)] = found
            return _load(name, folder, module, digest, data), json.loads(json.dumps(meta))
    built = build()
    exprs, args, doc, meta = built[:4]
    fn = generate(name, exprs, args, doc, cse=cse,
                  arg_docs=built[4] if len(built) > 4 else None)
    digest = Path(fn.source_path).stem.rpartition("-")[2]
    meta_text = json.dumps(meta, ensure_ascii=False, allow_nan=False)
    entry = ('{"key":' + text + ',"digest":"' + digest + '","meta":' + meta_text + "}\n")
    try:
        _write_atomic(path, entry)
    except OSError as exc:
        raise InputError(f"cannot write generated code to {folder}: {_reason(exc)} (set "
                         f"{ENV} to a writable folder)") from None
    meta = json.loads(meta_text)
    _MANIFESTS[(str(folder), text)] = (digest, meta)
    return fn, json.loads(meta_text)
