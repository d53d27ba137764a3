"""The report pipeline: run the studies (cached), assess the claims, write the report atomically.

``build()`` does, for the selected chapters (``ch2``, ``ch3``, ...; default: every chapter with a
registered study or a claims file):

1. import every module of :mod:`reports.studies` (each registers its studies with
   :func:`reports.study.study`; a module that fails to import counts as a crashed study of the
   chapter its name starts with);
2. run each study of those chapters, or take its result from ``build/cache/`` (key:
   :func:`reports.cache.study_key`); ``jobs > 1`` runs them in a process pool, the results are
   ordered as registered, never by completion;
3. JSON round-trip every result (so a cached and an uncached build are byte-identical), check it
   (a value for a claim that no claims file has, a table cell naming an unknown claim, or two
   studies regenerating the same claim/table/figure, is an error), and assess every claim
   (:mod:`reports.ledger`);
4. write the whole report into ``build/.report-tmp-<random>/`` and swap it in for
   ``build/report/``: the old report is renamed to ``.report-old-<random>``, the new one renamed
   to ``report``, the old one deleted.  An interrupted build (exception, Ctrl-C, kill) leaves the
   previous ``build/report/`` whole; a build that finds ``report/`` missing but a
   ``.report-old-*`` present (killed between the two renames) restores it first, and stale
   temporary folders are removed.  The temporary folder is made before the studies run, so an
   output folder that cannot be written fails at once; it gets the usual permissions (``0777``
   less the umask: ``0755`` under ``022``), not ``mkdtemp``'s ``0700``.

One build at a time per build folder (:class:`_Lock`: an ``flock`` on an open descriptor of the
build folder itself, held for the whole build, so deleting a lock file cannot let a second build
in).  Output problems (``--out ''``, ``--out`` naming a file or a path under one, a read-only or
full output folder) are one :class:`~derive.errors.InputError` line, ``cannot write the report
to DIR: permission denied`` (exit 2), and the previous report stays whole.

Generated code (:mod:`derive.codegen`) goes to ``<build folder>/gen`` for the build and its
worker processes, unless ``$PIDKIT_GEN_DIR`` is set; the study and figure caches are
``<build folder>/cache`` (:mod:`reports.cache`; an unusable entry is recomputed with one warning
line on stderr, listed under ``warnings`` in the result).

``--only ch3`` builds that chapter alone, and the resulting ``build/report/`` *replaces* the
previous report (the ledger then holds only ch3's claims; the pages say so).  Merging partial
builds into an older full report would mix results of different sources, so we do not.

The build folder is ``$PIDKIT_BUILD_DIR`` if set, else ``build/`` beside ``pyproject.toml``.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import copy
import errno
import fcntl
import importlib
import json
import os
import pickle
import pkgutil
import re
import secrets
import shutil
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

from derive import codegen
from derive.errors import InputError
from reports import catalogue as catalogue_mod
from reports import claims as claims_mod
from reports import figures, ledger, provenance, render
from reports.cache import (
    FORMAT,
    ROOT,
    Cache,
    Warnings,
    canonical_json,
    library_versions,
    sha256_text,
    source_digest,
    study_key,
)
from reports.claims import ClaimsError
from reports.study import ARTIFACT_STATUSES, REGISTRY, StudyOutput, StudySpec, jsonable

REPORT = "report"
TMP_PREFIX = ".report-tmp-"
OLD_PREFIX = ".report-old-"
CHAPTER_RE = claims_mod.CHAPTER_FILE


def repo_root() -> Path:
    """The folder containing ``pyproject.toml`` above the package."""
    for d in Path(__file__).resolve().parents:
        if (d / "pyproject.toml").is_file():
            return d
    return ROOT


def build_dir(override: str | Path | None = None) -> Path:
    """``override``, else ``$PIDKIT_BUILD_DIR``, else ``<repo>/build``."""
    if override is not None:
        return Path(override)
    env = os.environ.get("PIDKIT_BUILD_DIR")
    return Path(env) if env else repo_root() / "build"


@dataclass
class StudyRun:
    """One study of the build: its identity, its cache key and its (JSON) result or error."""

    key: str
    chapter: str
    name: str
    title: str
    module: str
    settings: dict
    cache_key: str = ""
    output: dict | None = None
    error: str | None = None
    traceback: str = ""
    cached: bool = False
    seconds: float = 0.0


@dataclass
class BuildResult:
    report_dir: Path
    chapters: list[str]
    partial: bool
    summary: dict
    crashed: list[dict] = field(default_factory=list)
    studies: int = 0
    cache_hits: int = 0
    cache_misses: int = 0
    figure_cache_hits: int = 0
    wall_time: float = 0.0
    warnings: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {
            "report": str(self.report_dir),
            "chapters": list(self.chapters),
            "partial": self.partial,
            **self.summary,
            "crashed": list(self.crashed),
            "studies": self.studies,
            "cache_hits": self.cache_hits,
            "cache_misses": self.cache_misses,
            "figure_cache_hits": self.figure_cache_hits,
            "wall_time": round(self.wall_time, 3),
            "warnings": list(self.warnings),
        }


# ---------------------------------------------------------------------------------------------
# discovery and chapter selection


def section_key(title: str) -> tuple:
    """Order studies as the thesis does: by the section number their title starts with
    ("3.2 ..." < "3.3 ..." < "3.10 ..."); titles without a number go last."""
    m = re.match(r"\s*(\d+(?:\.\d+)*)", title)
    return (0, tuple(int(x) for x in m.group(1).split("."))) if m else (1, (), title)


def chapter_of_module(name: str) -> str | None:
    m = CHAPTER_RE.match(name)
    return m.group(0) if m else None


def discover() -> tuple[dict[str, list[StudySpec]], list[tuple[str, str | None, str, str]]]:
    """Import every module of :mod:`reports.studies`; return the registry and import failures
    ``(module, chapter or None, error, traceback)``."""
    import reports.studies as package

    failures = []
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        name = f"{package.__name__}.{info.name}"
        try:
            importlib.import_module(name)
        except Exception as exc:
            failures.append((name, chapter_of_module(info.name), _describe(exc),
                             traceback.format_exc()))
    return REGISTRY, failures


def select_chapters(requested, registry, claims_dir, entries,
                    extra=()) -> tuple[list[str], bool]:
    """The chapters to build (sorted) and whether that is a partial build.

    Available: chapters with a registered study, a claims file, or (``extra``) a study module that
    failed to import; ``--only`` may also name any chapter of the catalogue.
    """
    available = {ch for ch, specs in registry.items() if specs}
    available |= set(claims_mod.claim_files(claims_dir)) | {ch for ch in extra if ch}
    if not requested:
        if not available:
            raise InputError("nothing to build: no study in reports/studies and no claims file "
                             "in reports/claims")
        return sorted(available, key=catalogue_mod.chapter_sort_key), False
    known = available | {e.chapter_name for e in entries}
    chosen = []
    for ch in requested:
        ch = ch.strip()
        if ch not in known:
            names = ", ".join(sorted(known, key=catalogue_mod.chapter_sort_key)) or "none"
            raise InputError(f"unknown chapter {ch!r} (known: {names})")
        if ch not in chosen:
            chosen.append(ch)
    chosen.sort(key=catalogue_mod.chapter_sort_key)
    return chosen, set(chosen) != available


def _ledger_entries(entries_all, chosen, partial, declared):
    """The catalogue entries the ledger lists: those of the built chapters, plus appendix
    entries (chapters ``chA``, ``chB``, ...: the appendices hold the models and data of the
    chapters' studies, which declare them) — all of them in a full build (an undeclared
    appendix table is then ``missing``), the declared ones in a partial build."""
    built = set(catalogue_mod.for_chapters(entries_all, chosen))
    return [e for e in entries_all
            if e in built or (not e.chapter_name[2:].isdigit()
                              and (not partial or e.id in declared))]


# ---------------------------------------------------------------------------------------------
# running studies


def _describe(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {' '.join(str(exc).split())}"


def execute(func, settings: dict) -> tuple[dict | None, str | None, str, float]:
    """Run one study function (in this or a worker process): ``(payload, error, tb, seconds)``.

    The payload is the JSON round-trip of ``StudyOutput.to_dict()``.
    """
    t0 = time.perf_counter()
    try:
        out = func(copy.deepcopy(settings))
        if not isinstance(out, StudyOutput):
            raise TypeError(f"the study returned {type(out).__name__}, not StudyOutput")
        payload = json.loads(canonical_json(jsonable(out.to_dict())))
        return payload, None, "", time.perf_counter() - t0
    except Exception as exc:
        return None, _describe(exc), traceback.format_exc(), time.perf_counter() - t0


def _kinds(mapping: dict, types: dict) -> str | None:
    """Why ``mapping`` lacks a field of ``types`` ({name: type or tuple}), or ``None``."""
    if not isinstance(mapping, dict):
        return f"{type(mapping).__name__}, not an object"
    for name, kind in types.items():
        if name not in mapping:
            return f"no {name!r}"
        if not isinstance(mapping[name], kind):
            return f"{name!r} is {type(mapping[name]).__name__}"
    return None


#: The fields the pipeline and the renderer read from a study's payload (StudyOutput.to_dict()).
_VALUE_FIELDS = {"regenerated": object, "corrected": object, "settings": dict,
                 "downstream": bool, "note": str}
_ITEM_FIELDS = {
    "tables": {"id": str, "title": str, "columns": list, "rows": list, "notes": str},
    "figures": {"id": str, "title": str, "panels": list, "layout": list, "note": str},
    "artifacts": {"id": str, "status": str, "reason": str},
    "sections": {"title": str, "html": str},
}


def payload_problem(payload) -> str | None:
    """Why ``payload`` is not the JSON of a :class:`~reports.study.StudyOutput` the report can
    use, or ``None``: an object with exactly ``values`` (claim id -> the five fields of
    :meth:`StudyOutput.value`), ``tables``, ``figures``, ``artifacts`` and ``sections`` (lists of
    objects with the fields the renderer reads; table rows are lists, figure panels objects,
    artifact statuses known), not all empty.  A cached entry must pass this to be used: an empty
    or truncated payload would silently remove content from the report.  (Empty results are
    therefore never cached: such a study is simply recomputed.)"""
    if not isinstance(payload, dict):
        return f"a {type(payload).__name__}, not an object"
    expected = {"values", *_ITEM_FIELDS}
    if set(payload) != expected:
        missing, extra = sorted(expected - set(payload)), sorted(set(payload) - expected)
        return "fields " + ", ".join([f"missing {m!r}" for m in missing]
                                     + [f"unexpected {e!r}" for e in extra])
    values = payload["values"]
    if not isinstance(values, dict):
        return "'values' is not an object"
    for cid, rec in values.items():
        why = _kinds(rec, _VALUE_FIELDS)
        if why:
            return f"value {cid!r}: {why}"
    for part, fields in _ITEM_FIELDS.items():
        items = payload[part]
        if not isinstance(items, list):
            return f"{part!r} is not a list"
        for i, item in enumerate(items):
            why = _kinds(item, fields)
            if why:
                return f"{part}[{i}]: {why}"
            if part == "tables" and not all(isinstance(r, list) for r in item["rows"]):
                return f"tables[{i}]: a row is not a list"
            if part == "figures" and not all(isinstance(p, dict) for p in item["panels"]):
                return f"figures[{i}]: a panel is not an object"
            if part == "artifacts" and item["status"] not in ARTIFACT_STATUSES:
                return f"artifacts[{i}]: unknown status {item['status']!r}"
    if not any(payload.values()):
        return "empty"
    return None


def svg_problem(text) -> str | None:
    """Why a cached figure is not SVG text, or ``None``."""
    if not isinstance(text, str):
        return f"a {type(text).__name__}, not text"
    return None if "<svg" in text[:4096] and text.rstrip().endswith("</svg>") else "not SVG"


def _init_worker(gen: str) -> None:
    """Worker processes of ``--jobs N`` write generated code where the build does."""
    os.environ[codegen.ENV] = gen


def _picklable(func) -> bool:
    try:
        pickle.dumps(func)
        return True
    except Exception:
        return False


def run_studies(specs: list[StudySpec], cache: Cache, *, jobs: int = 1, sources: str,
                versions: dict, progress: bool = False) -> list[StudyRun]:
    """Every study's result (from the cache when a verified entry exists), in ``specs`` order."""
    runs = [StudyRun(key=s.key, chapter=s.chapter, name=s.name, title=s.title, module=s.module,
                     settings=jsonable(s.settings),
                     cache_key=study_key(s.key, s.settings, sources, versions)) for s in specs]
    todo = []
    for run, spec in zip(runs, specs, strict=True):
        payload = cache.load(run.cache_key, check=payload_problem)
        if payload is not None:
            run.output, run.cached = payload, True
        else:
            todo.append((run, spec))
    from tqdm import tqdm

    pool, futures, local = None, {}, todo
    if jobs > 1 and len(todo) > 1:
        # submit before the progress bar exists: the workers fork without its monitor thread
        pool = cf.ProcessPoolExecutor(max_workers=min(jobs, len(todo)), initializer=_init_worker,
                                      initargs=(str(codegen.gen_dir()),))
        local = [(run, spec) for run, spec in todo if not _picklable(spec.func)]
        in_process = {id(run) for run, _ in local}
        for run, spec in todo:
            if id(run) not in in_process:
                futures[pool.submit(execute, spec.func, spec.settings)] = run
    bar = tqdm(total=len(runs), initial=len(runs) - len(todo), desc="pidkit build",
               unit="study", file=sys.stderr, disable=None if progress else True, leave=False)
    try:
        for run, spec in local:
            bar.set_postfix_str(run.key)
            _finish(run, execute(spec.func, spec.settings), cache)
            bar.update()
        for fut in cf.as_completed(futures):
            run = futures[fut]
            try:
                result = fut.result()
            except Exception as exc:  # the worker process died
                result = (None, _describe(exc), "", 0.0)
            _finish(run, result, cache)
            bar.set_postfix_str(run.key)
            bar.update()
    finally:
        bar.close()
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    return runs


def _finish(run: StudyRun, result, cache: Cache) -> None:
    run.output, run.error, run.traceback, run.seconds = result
    if run.output is not None and payload_problem(run.output) is None:
        cache.store(run.cache_key, run.output)


# ---------------------------------------------------------------------------------------------
# checking results


def collect_values(runs: list[StudyRun]) -> dict[str, tuple[str, dict]]:
    values: dict[str, tuple[str, dict]] = {}
    for run in runs:
        for cid, rec in (run.output or {}).get("values", {}).items():
            if cid in values:
                raise ClaimsError(f"claim {cid!r} regenerated by two studies: "
                                  f"{values[cid][0]} and {run.key}")
            values[cid] = (run.key, rec)
    return values


def check_outputs(runs: list[StudyRun], claim_ids: set[str], all_entries) -> dict[str, dict]:
    """Table/figure ids unique (also as file names), table claim cells known; the declared
    artifact statuses (id -> {status, reason}) of catalogued artifacts."""
    owners: dict[str, str] = {}
    slugs: dict[str, str] = {}
    catalogued = {e.id for e in all_entries}
    declared: dict[str, dict] = {}
    for run in runs:
        out = run.output or {}
        for kind, items in (("table", out.get("tables", [])), ("figure", out.get("figures", []))):
            for item in items:
                ident = f"{kind}:{item['id']}"
                if ident in owners:
                    raise ClaimsError(f"{kind} {item['id']!r} written by two studies: "
                                      f"{owners[ident]} and {run.key}")
                owners[ident] = run.key
                s = f"{kind}:{render.slug(item['id'])}"
                if s in slugs and slugs[s] != item["id"]:
                    raise ClaimsError(f"{kind} ids {slugs[s]!r} and {item['id']!r} give the "
                                      f"same file name")
                slugs[s] = item["id"]
        for t in out.get("tables", []):
            for row in t.get("rows", []):
                for cell in row:
                    cid = cell.get("claim") if isinstance(cell, dict) else None
                    if cid is not None and cid not in claim_ids:
                        raise ClaimsError(f"study {run.key}: table {t['id']!r} shows claim "
                                          f"{cid!r}, which no claims file has")
        for a in out.get("artifacts", []):
            if a["id"] not in catalogued:
                raise ClaimsError(f"study {run.key} declares artifact {a['id']!r}, which is not "
                                  f"in the thesis catalogue")
            prev = declared.get(a["id"])
            if prev and (prev["status"], prev["reason"]) != (a["status"], a.get("reason", "")):
                raise ClaimsError(f"artifact {a['id']!r} declared {prev['status']!r} by "
                                  f"{prev['study']} and {a['status']!r} by {run.key}")
            declared[a["id"]] = {"status": a["status"], "reason": a.get("reason", ""),
                                 "study": run.key}
    return declared


# ---------------------------------------------------------------------------------------------
# the atomic report folder


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(OSError):
            path.unlink()


def recover(build: Path) -> None:
    """Restore a report lost between the two renames of a swap; remove stale temporary folders."""
    report = build / REPORT
    olds = sorted(build.glob(OLD_PREFIX + "*"), key=lambda p: p.stat().st_mtime)
    if not report.exists() and not report.is_symlink() and olds:
        os.rename(olds.pop(), report)
    for p in olds + list(build.glob(TMP_PREFIX + "*")):
        _remove(p)


def report_tmp(build: Path) -> Path:
    """A new empty ``build/.report-tmp-<random>/`` with mode ``0777`` less the umask (``0755``
    under the usual ``022``; :func:`tempfile.mkdtemp` would make it ``0700``)."""
    while True:
        path = build / f"{TMP_PREFIX}{secrets.token_hex(6)}"
        try:
            os.mkdir(path, 0o777)
            return path
        except FileExistsError:
            continue


def swap_in(tmp: Path, build: Path) -> None:
    """Rename ``tmp`` to ``build/report`` (the previous report aside, then deleted); if the second
    rename fails the previous report is put back."""
    report = build / REPORT
    old = None
    if report.exists() or report.is_symlink():
        old = Path(tempfile.mkdtemp(prefix=OLD_PREFIX, dir=build))
        os.rmdir(old)
        os.rename(report, old)
    try:
        os.rename(tmp, report)
    except BaseException:
        if old is not None:
            os.rename(old, report)
        raise
    if old is not None:
        _remove(old)


#: errno values that mean "the output folder cannot take the report" (not a bug of ours).
OUTPUT_ERRNOS = frozenset(getattr(errno, name) for name in (
    "EACCES", "EPERM", "EROFS", "ENOSPC", "EDQUOT", "EFBIG", "ENOTDIR", "EISDIR", "EEXIST",
    "ENAMETOOLONG", "ELOOP", "EMLINK", "ENOENT", "EIO") if hasattr(errno, name))


def _within(path, folder: Path) -> bool:
    try:
        Path(os.path.abspath(os.fsdecode(path))).relative_to(os.path.abspath(folder))
        return True
    except ValueError:
        return False


def output_error(build: Path, exc: OSError) -> InputError | None:
    """``cannot write the report to DIR: <reason>`` for an error writing the build folder (an
    ``OUTPUT_ERRNOS`` error on a path inside it, or on no path, as a full disk's ``write``),
    else ``None`` (the error is something else and passes through)."""
    if exc.errno not in OUTPUT_ERRNOS:
        return None
    names = [n for n in (exc.filename, exc.filename2) if n is not None]
    if names and not any(_within(n, build) or _within(build, n) for n in names):
        return None
    reason = exc.strerror or os.strerror(exc.errno)
    return InputError(f"cannot write the report to {build}: {reason[:1].lower()}{reason[1:]}")


def prepare_output(out: str | Path | None) -> Path:
    """The build folder (:func:`build_dir`), created; ``InputError`` when it cannot be."""
    if out is not None and os.fspath(out) == "":
        raise InputError("cannot write the report to '': the folder name is empty")
    build = build_dir(out)
    if build.exists() and not build.is_dir():
        raise InputError(f"cannot write the report to {build}: not a directory")
    try:
        build.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise (output_error(build, exc) or exc) from None
    return build


class _Lock:
    """One build at a time per build folder: an exclusive ``flock`` on an open descriptor of the
    build folder itself, held for the whole build.

    A lock *file* would not do: deleted while a build holds it, the next build creates and locks
    a new file (another inode) and runs beside the first; the folder cannot be deleted from
    under the build without deleting the build.  Where the file system refuses ``flock`` on a
    folder (some network file systems), the lock falls back to ``.build.lock`` with the usual
    check (after locking, the path must still name the locked inode, else lock again), which
    covers a lock file replaced between open and lock but not one deleted while held.
    """

    FILE = ".build.lock"

    def __init__(self, build: Path):
        self.build = build
        self.fd: int | None = None

    def _busy(self):
        return InputError(f"another pidkit build is running in {self.build}")

    def __enter__(self):
        fd = os.open(self.build, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | os.O_CLOEXEC)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise self._busy() from None
        except OSError:  # flock on a folder refused: the lock file
            os.close(fd)
            fd = self._lock_file()
        self.fd = fd
        return self

    def _lock_file(self) -> int:
        path = self.build / self.FILE
        while True:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                raise self._busy() from None
            try:
                st = os.stat(path)
            except FileNotFoundError:
                st = None
            fst = os.fstat(fd)
            if st is not None and (st.st_dev, st.st_ino) == (fst.st_dev, fst.st_ino):
                return fd
            os.close(fd)  # replaced or deleted between open and lock: lock the new one

    def __exit__(self, *exc):
        if self.fd is not None:
            fcntl.flock(self.fd, fcntl.LOCK_UN)
            os.close(self.fd)
            self.fd = None


# ---------------------------------------------------------------------------------------------
# build


def _figure_svg(cache: Cache, versions: dict):
    figures_src = sha256_text(Path(figures.__file__).read_text(encoding="utf-8"))

    def svg(fig: dict) -> str:
        key = sha256_text(canonical_json({"format": FORMAT, "figure": fig,
                                          "renderer": figures_src,
                                          "matplotlib": versions.get("matplotlib")}))
        text = cache.load(key, check=svg_problem)
        if text is None:
            text = figures.render_svg(fig)
            cache.store(key, text)
        return text

    return svg


def build(
    *,
    chapters: list[str] | None = None,
    jobs: int = 1,
    use_cache: bool = True,
    out: str | Path | None = None,
    registry: dict[str, list[StudySpec]] | None = None,
    claims_dir: str | Path | None = None,
    catalogue: list | None = None,
    root: str | Path | None = None,
    progress: bool = False,
) -> BuildResult:
    """Regenerate the report into ``<out>/report`` (``out`` defaults to :func:`build_dir`).

    ``registry`` (default: the studies discovered in :mod:`reports.studies`), ``claims_dir``
    (default ``reports/claims``), ``catalogue`` (default :func:`reports.catalogue.load`) and
    ``root`` (the source tree hashed into the cache keys and asked for its git commit; default
    the repository) exist so tests can build fake studies into a temporary folder.
    Raises :class:`~derive.errors.InputError` (bad chapter, invalid claims, inconsistent study
    results) before touching the previous report.
    """
    t0 = time.perf_counter()
    if jobs < 1:
        raise InputError(f"jobs must be >= 1, not {jobs}")
    root = Path(root) if root is not None else repo_root()
    entries_all = catalogue if catalogue is not None else catalogue_mod.load()
    failures: list = []
    if registry is None:
        registry, failures = discover()
    chosen, partial = select_chapters(chapters, registry, claims_dir, entries_all,
                                      extra=[f[1] for f in failures])
    claims = claims_mod.load_chapters(chosen, claims_dir)
    build = prepare_output(out)
    try:
        return _locked_build(build, t0=t0, chosen=chosen, partial=partial, claims=claims,
                             registry=registry, failures=failures, entries_all=entries_all,
                             jobs=jobs, use_cache=use_cache, root=root, progress=progress)
    except OSError as exc:
        err = output_error(build, exc)
        if err is None:
            raise
        raise err from None


def _warnings() -> Warnings:
    """Cache warnings on stderr, above the progress bar when there is one."""
    from tqdm import tqdm

    return Warnings(lambda line: tqdm.write(line, file=sys.stderr))


def _locked_build(build: Path, *, t0, chosen, partial, claims, registry, failures, entries_all,
                  jobs, use_cache, root, progress) -> BuildResult:
    with _Lock(build):
        recover(build)
        tmp = report_tmp(build)  # first write: an unwritable folder fails before the studies
        try:
            with codegen.use_gen_dir(build / "gen"):
                warn = _warnings()
                cache = Cache(build / "cache", read=use_cache, warn=warn)
                fig_cache = Cache(build / "cache", read=use_cache, warn=warn)
                result = _build_into(tmp, build, chosen=chosen, partial=partial,
                                     claims=claims, registry=registry, failures=failures,
                                     entries_all=entries_all, jobs=jobs, cache=cache,
                                     fig_cache=fig_cache, root=root, progress=progress)
            swap_in(tmp, build)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    result.warnings = list(warn.messages)
    result.wall_time = time.perf_counter() - t0
    return result


def _build_into(tmp: Path, build: Path, *, chosen, partial, claims, registry, failures,
                entries_all, jobs, cache, fig_cache, root, progress) -> BuildResult:
    """Run the studies and write the whole report into ``tmp``."""
    versions = library_versions()
    sources = source_digest(root)
    specs = [s for ch in chosen
             for s in sorted(registry.get(ch, []), key=lambda sp: section_key(sp.title))]
    runs = run_studies(specs, cache, jobs=jobs, sources=sources, versions=versions,
                       progress=progress)
    for module, ch, error, tb in failures:
        if ch is None or ch in chosen:
            name = module.rsplit(".", 1)[-1]
            runs.append(StudyRun(key=f"{ch or '?'}/{name}", chapter=ch or "?", name=name,
                                 title=f"{name} (failed to import)", module=module,
                                 settings={}, error=f"import failed: {error}", traceback=tb))
    values = collect_values(runs)
    claim_entries = ledger.claim_entries(claims, values)
    declared = check_outputs(runs, {c.id for c in claims}, entries_all)
    for r in runs:
        figures.annotate(r.output)  # status, simulated, caption of each figure record
    entries = _ledger_entries(entries_all, chosen, partial, declared)
    artifacts = ledger.artifact_entries(entries, declared, render.planned_files(runs))
    studies = {r.key: {"cache_key": r.cache_key, "title": r.title, "module": r.module,
                       "settings": r.settings, "status": "crashed" if r.error else "ok"}
               for r in runs}
    doc = ledger.document(claim_entries, artifacts,
                          provenance.provenance(chosen, partial, sources, studies, root))
    summary = ledger.summary(doc)
    render.write_report(tmp, doc=doc, runs=runs, entries=entries, summary=summary,
                        chapters=chosen, claim_chapters={c.id: c.chapter for c in claims},
                        svg=_figure_svg(fig_cache, versions))
    return BuildResult(
        report_dir=build / REPORT, chapters=chosen, partial=partial, summary=summary,
        crashed=[{"study": r.key, "error": r.error} for r in runs if r.error],
        studies=len(runs), cache_hits=cache.hits, cache_misses=cache.misses,
        figure_cache_hits=fig_cache.hits,
    )


def read_ledger(out: str | Path | None = None) -> dict:
    """The ``ledger.json`` of the last build (InputError when there is none)."""
    path = build_dir(out) / REPORT / "ledger.json"
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"no build found ({path} is missing): run 'pidkit build' first") from None
    except ValueError as exc:
        raise InputError(f"{path} is not valid JSON ({exc}): run 'pidkit build' again") from None
