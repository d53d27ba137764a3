"""The report pipeline: run the studies (cached), assess the claims, write the report atomically.

``build()`` does, for the selected chapters (``ch2``, ``ch3``, ...; default: every chapter with a
registered study or a claims file):

1. import every module of :mod:`reports.studies` (each registers its studies with
   :func:`reports.study.study`; a module that fails to import counts as a crashed study of the
   chapter its name starts with);
2. run each study of those chapters, or take its result from ``build/cache/`` (key:
   :func:`reports.cache.study_key`); ``jobs > 1`` runs them in a process pool, the slowest
   first (their times in the previous ``timings.json``), and renders every figure missing from
   the figure cache in the same pool as soon as its study's result is in
   (:class:`FigureSet`); the results are ordered as registered, never by completion, and the
   report is byte-identical to a ``jobs 1`` build;
3. JSON round-trip every result (so a cached and an uncached build are byte-identical), check it
   (a value for a claim that no claims file has, a table cell naming an unknown claim, or two
   studies regenerating the same claim/table/figure, is an error), and assess every claim
   (:mod:`reports.ledger`); run the derivations' quick checks in this process
   (:mod:`reports.quick_checks`; their result cached by the source digest, like a study's: a
   failing check is shown failed on the derivations page and in the build's ``quick_checks``
   summary, never an abort);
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

Warm builds (nothing to recompute) do as little as the inputs allow:

- the registry of the studies (keys, titles, settings, modules) is kept in the cache under the
  source digest and the library versions (:func:`known_registry`): the study modules (SciPy,
  SymPy, python-control) are imported only when a study has to run;
- a cache entry is verified on its bytes as stored, never re-encoded (:mod:`reports.cache`);
- the report folder holds ``.pidkit-manifest.json``: the fingerprint of everything the report
  is made from (:func:`report_inputs`: chapters, source digest, library versions, git state,
  the text of the renderer -- every file of ``reports/`` outside ``reports/studies`` --, the
  claims files, the catalogue, and per study its key, cache key, entry hash, title, module and
  function) and the sha256 of every file.  A build whose fingerprint equals the manifest's and
  whose report files still have their recorded hashes leaves the report as it is (nothing
  rendered, nothing written; ``unchanged`` in the result).  Rendering is deterministic, so that
  report is the one the build would write;
- otherwise the report is written into the temporary folder as before, and every file whose
  bytes (and mode) equal the previous report's file at the same path is replaced by a hard link
  to it (:func:`keep_unchanged`): an unchanged page, table or figure keeps its inode and mtime,
  and the swap still replaces the report folder as a whole.

Per-study wall times (this build's, and for a cached result the time of the run that computed
it) are in the result (``timings``), printed by ``pidkit build`` and written to
``<build folder>/timings.json`` (:func:`reports.provenance.write_timings`) -- outside the report
folder, whose files are byte-reproducible while times are not.  With ``progress=True`` a tqdm
bar on a terminal (stderr), else one plain line per finished study (CI logs).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import copy
import dataclasses
import errno
import fcntl
import hashlib
import importlib
import json
import os
import pickle
import pkgutil
import re
import secrets
import shutil
import stat
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING

from derive import codegen
from derive._lazy import LazyModule
from derive.errors import InputError
from reports import catalogue as catalogue_mod
from reports import claims as claims_mod
from reports import provenance
from reports.cache import (
    FORMAT,
    ROOT,
    Cache,
    Warnings,
    canonical_json,
    entry_hash,
    library_versions,
    sha256_text,
    source_digest,
    study_key_json,
)
from reports.claims import ClaimsError

if TYPE_CHECKING:
    from reports.study import StudySpec

# Imported on first use: a warm build that finds nothing changed needs none of them.
figures = LazyModule("reports.figures", globals())  # matplotlib
ledger = LazyModule("reports.ledger", globals())
render = LazyModule("reports.render", globals())  # jinja2
study_mod = LazyModule("reports.study", globals(), "study_mod")  # numpy
quick_checks = LazyModule("reports.quick_checks", globals())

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
    function: str = ""  # the study function's name (the report links to its source)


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
    #: per study: {"study", "cached", "seconds" (this build), "computed_seconds" (the run that
    #: computed the result in use; None when unknown)} -- not reproducible, never in the report
    timings: list[dict] = field(default_factory=list)
    #: True when the report was left as it was (its inputs had not changed)
    unchanged: bool = False
    #: the quick checks of the derivations (:mod:`reports.quick_checks`): {"total", "passed",
    #: "failed": [registry key, ...]}
    quick_checks: dict = field(default_factory=lambda: {"total": 0, "passed": 0, "failed": []})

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
            "unchanged": self.unchanged,
            "quick_checks": copy.deepcopy(self.quick_checks),
            "timings": [dict(t) for t in self.timings],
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
    return study_mod.REGISTRY, failures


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
        if not isinstance(out, study_mod.StudyOutput):
            raise TypeError(f"the study returned {type(out).__name__}, not StudyOutput")
        payload = json.loads(canonical_json(study_mod.jsonable(out.to_dict())))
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
    "sections": {"title": str, "blocks": list},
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
            if part == "artifacts" and item["status"] not in study_mod.ARTIFACT_STATUSES:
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
                versions: dict, progress: bool = False, figure_set: FigureSet | None = None,
                expected: dict[str, float] | None = None) -> list[StudyRun]:
    """Every study's result (from the cache when a verified entry exists), in ``specs`` order.

    ``jobs > 1``: the studies to compute run in a pool of ``jobs`` worker processes, the most
    expensive first (``expected``: study key -> seconds of an earlier run; studies without a
    time go first, in registered order), so the long ones do not start last and leave a core
    idle at the end; with ``figure_set``, the figures of every result missing from the figure
    cache render in the same pool as soon as the result is in (:meth:`FigureSet.submit`).
    The results are ordered as ``specs`` whatever the completion order.

    ``progress``: a tqdm bar on stderr when it is a terminal, else one plain line per computed
    study (:class:`Progress`); each run's ``seconds`` is the time it took here (the load for a
    cached result)."""
    runs = [StudyRun(key=s.key, chapter=s.chapter, name=s.name, title=s.title, module=s.module,
                     settings=study_mod.jsonable(s.settings),
                     function=getattr(s.func, "__name__", "")) for s in specs]
    todo = []
    for run, spec in zip(runs, specs, strict=True):
        t0 = time.perf_counter()
        run.cache_key = study_key_json(run.key, run.settings, sources, versions)
        payload = cache.load(run.cache_key, check=payload_problem)
        if payload is not None:
            run.output, run.cached = payload, True
            run.seconds = time.perf_counter() - t0
        else:
            todo.append((run, spec))
    pool, futures, local = None, {}, todo
    drawn = [] if figure_set is None or jobs == 1 else [
        f for run in runs if run.cached for f in figure_set.missing(run.output)]
    if jobs > 1 and (len(todo) + len(drawn) > 1 or (todo and figure_set is not None)):
        # submit before the progress bar exists: the workers fork without its monitor thread
        # (with the fork start method all workers start on the first submit; matplotlib is
        # imported already, by the FigureSet, so they inherit it)
        # (the figures of the results to compute are not known yet: then all ``jobs``)
        workers = jobs if todo and figure_set is not None else min(jobs, len(todo) + len(drawn))
        pool = cf.ProcessPoolExecutor(max_workers=workers, initializer=_init_worker,
                                      initargs=(str(codegen.gen_dir()),))
        local = [(run, spec) for run, spec in todo if not _picklable(spec.func)]
        in_process = {id(run) for run, _ in local}
        for run, spec in _costliest_first(todo, expected or {}):
            if id(run) not in in_process:
                futures[pool.submit(execute, spec.func, spec.settings)] = run
        if figure_set is not None:
            figure_set.submit(pool, drawn)
    bar = Progress(len(runs), len(runs) - len(todo), progress and bool(todo or pool))
    try:
        for run, spec in local:
            bar.start(run.key)
            _finish(run, execute(spec.func, spec.settings), cache)
            bar.done(run)
            if pool is not None and figure_set is not None:
                figure_set.submit(pool, figure_set.missing(run.output))
        for fut in cf.as_completed(futures):
            run = futures[fut]
            try:
                result = fut.result()
            except Exception as exc:  # the worker process died
                result = (None, _describe(exc), "", 0.0)
            _finish(run, result, cache)
            bar.done(run)
            if figure_set is not None:
                figure_set.submit(pool, figure_set.missing(run.output))
        if pool is not None and figure_set is not None:
            figure_set.collect(bar)
    finally:
        bar.close()
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    return runs


def _costliest_first(todo: list, expected: dict[str, float]) -> list:
    """``todo`` ((run, spec) pairs) with the studies of unknown cost first (registered order),
    then the others by decreasing ``expected`` seconds (longest processing time first)."""
    def cost(item):
        t = expected.get(item[0].key)
        return (0, 0.0) if not isinstance(t, (int, float)) else (1, -float(t))
    return sorted(todo, key=cost)


def expected_seconds(build: Path, fallback: Path | None = None) -> dict[str, float]:
    """Study key -> seconds its computation took in the build that wrote ``build``'s
    ``timings.json``, else (a new build folder) ``fallback``'s -- the default build folder's:
    only the order the studies start in depends on it, never a result."""
    for folder in (build, fallback):
        rows = provenance.read_timings(folder).get("studies") if folder is not None else None
        if isinstance(rows, dict) and rows:
            return {k: v["computed_seconds"] for k, v in rows.items()
                    if isinstance(v, dict)
                    and isinstance(v.get("computed_seconds"), (int, float))}
    return {}


class Progress:
    """The progress of ``pidkit build``'s studies on stderr: a tqdm bar (study names and
    times) when stderr is a terminal, else one plain line per finished study (CI logs:
    ``pidkit build: [3/19] ch3/examples 12.3 s``); nothing when ``enabled`` is false."""

    def __init__(self, total: int, done: int, enabled: bool):
        self.total, self.count = total, done
        self.enabled = enabled
        self.bar = None
        if enabled and _isatty(sys.stderr):
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=done, desc="pidkit build", unit="study",
                            file=sys.stderr, leave=False, dynamic_ncols=True)

    def start(self, key: str) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(f"{key} ...")

    def done(self, run: StudyRun) -> None:
        self.count += 1
        what = f"{run.key} {run.seconds:.1f} s" + (" (crashed)" if run.error else "")
        if self.bar is not None:
            self.bar.set_postfix_str(what)
            self.bar.update()
        elif self.enabled:
            sys.stderr.write(f"pidkit build: [{self.count}/{self.total}] {what}\n")
            sys.stderr.flush()

    def figures(self, done: int, total: int, seconds: float) -> None:
        """``done`` of the ``total`` figures rendered in the pool (one plain line at the end)."""
        what = f"figures {done}/{total} {seconds:.1f} s"
        if self.bar is not None:
            self.bar.set_postfix_str(what)
        elif self.enabled and done == total:
            sys.stderr.write(f"pidkit build: {what}\n")
            sys.stderr.flush()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _isatty(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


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


class FigureSet:
    """The SVG text of the build's figures, cached by content hash (key: the annotated figure
    dict, the text of ``reports/figures.py`` and the matplotlib version), called as
    ``svg(figure)`` by :func:`reports.render.write_figures`.

    With a process pool (``jobs > 1``), :meth:`submit` sends every figure of a study result
    that is not in the cache to the pool as soon as that result is in, so figures render on
    every core, beside the studies still running; :meth:`collect` waits for them.  A call then
    takes the worker's text.  Whatever no worker rendered (``jobs 1``; a worker that raised or
    died) is rendered here, on the call, as in a serial build -- so a malformed figure raises
    the same :class:`~reports.figures.FigureError` either way, and the bytes do not depend on
    where a figure was rendered (:func:`reports.figures.render_svg` is deterministic).
    """

    def __init__(self, cache: Cache, versions: dict):
        self.cache = cache
        self.renderer = sha256_text(Path(figures.__file__).read_text(encoding="utf-8"))
        self.matplotlib = versions.get("matplotlib")
        self.ready: dict[str, str] = {}
        self.pending: dict[cf.Future, str] = {}
        self._keys: dict[int, tuple[dict, str]] = {}

    def key(self, fig: dict) -> str:
        known = self._keys.get(id(fig))
        if known is not None and known[0] is fig:
            return known[1]
        key = sha256_text(canonical_json({"format": FORMAT, "figure": fig,
                                          "renderer": self.renderer,
                                          "matplotlib": self.matplotlib}))
        self._keys[id(fig)] = (fig, key)  # the dict is kept, so its id is not reused
        return key

    def _cached(self, key: str) -> str | None:
        text = self.ready.get(key)
        if text is None:
            text = self.cache.load(key, check=svg_problem)
            if text is not None:
                self.ready[key] = text
        return text

    def missing(self, output: dict | None) -> list[tuple[str, dict]]:
        """Annotate ``output``'s figures (:func:`reports.figures.annotate`, as the report
        does); ``(key, figure)`` of those neither in the cache nor sent to the pool."""
        if not output:
            return []
        figures.annotate(output)
        queued = set(self.pending.values())
        out = []
        for fig in output.get("figures", []):
            key = self.key(fig)
            if key not in queued and self._cached(key) is None:
                out.append((key, fig))
                queued.add(key)
        return out

    def submit(self, pool, todo: list[tuple[str, dict]]) -> None:
        """Send figures (:meth:`missing`) to the pool (none once it is broken: a worker
        died; they are then rendered here)."""
        for key, fig in todo:
            if key not in self.ready and key not in self.pending.values():
                try:
                    self.pending[pool.submit(figures.render_svg, fig)] = key
                except (cf.BrokenExecutor, RuntimeError):
                    return

    def collect(self, bar: Progress | None = None) -> None:
        """Wait for the figures sent to the pool; keep (and cache) what the workers rendered."""
        t0, total = time.perf_counter(), len(self.pending)
        for i, fut in enumerate(cf.as_completed(self.pending), 1):
            key = self.pending[fut]
            try:
                text = fut.result()
            except Exception:  # rendered, and its error raised, by __call__ in this process
                continue
            if svg_problem(text) is None:
                self.ready[key] = text
                self.cache.store(key, text)
            if bar is not None:
                bar.figures(i, total, time.perf_counter() - t0)
        self.pending.clear()

    def __call__(self, fig: dict) -> str:
        key = self.key(fig)
        text = self._cached(key)
        if text is None:
            text = figures.render_svg(fig)
            self.cache.store(key, text)
            self.ready[key] = text
        return text


def _figure_svg(cache: Cache, versions: dict) -> FigureSet:
    """``svg(figure) -> text``, cached (:class:`FigureSet`; also used by the plant report)."""
    return FigureSet(cache, versions)


def usable_cores() -> int:
    """The cores this process may run on (``os.sched_getaffinity`` where the system has it,
    else ``os.cpu_count()``): what ``--jobs`` defaults to."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def build(
    *,
    chapters: list[str] | None = None,
    jobs: int | None = 1,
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
    results) before touching the previous report.  A build whose inputs have not changed since
    the report was written leaves it as it is (module docstring; ``use_cache=False`` always
    rebuilds).  ``jobs``: worker processes for the studies and figures (``None``: the usable
    cores, :func:`usable_cores`, as ``pidkit build`` does; ``1``: none, all in this process).
    """
    t0 = time.perf_counter()
    if jobs is None:
        jobs = usable_cores()
    if jobs < 1:
        raise InputError(f"jobs must be >= 1, not {jobs}")
    root = Path(root) if root is not None else repo_root()
    entries_all = catalogue if catalogue is not None else catalogue_mod.load()
    sources = source_digest(root)
    versions = library_versions()
    failures: list = []
    discovered = remembered = registry is None
    if registry is None:
        registry = known_registry(out, sources, versions) if use_cache else None
        remembered = registry is not None
        if registry is None:
            registry, failures = discover()
    chosen, partial = select_chapters(chapters, registry, claims_dir, entries_all,
                                      extra=[f[1] for f in failures])
    build = prepare_output(out)
    try:
        return _locked_build(build, t0=t0, requested=chapters, chosen=chosen, partial=partial,
                             claims_dir=claims_dir, registry=registry, discovered=discovered,
                             remembered=remembered, failures=failures,
                             entries_all=entries_all, jobs=jobs, use_cache=use_cache, root=root,
                             progress=progress, sources=sources, versions=versions)
    except OSError as exc:
        err = output_error(build, exc)
        if err is None:
            raise
        raise err from None


def _warnings() -> Warnings:
    """Cache warnings on stderr, above the progress bar when there is one."""

    def emit(line: str) -> None:
        if "tqdm" in sys.modules:  # a bar may be showing: print above it
            sys.modules["tqdm"].tqdm.write(line, file=sys.stderr)
        else:
            sys.stderr.write(line + "\n")

    return Warnings(emit)


def _locked_build(build: Path, *, t0, requested, chosen, partial, claims_dir, registry,
                  discovered, remembered, failures, entries_all, jobs, use_cache, root, progress,
                  sources, versions) -> BuildResult:
    with _Lock(build):
        recover(build)
        warn = _warnings()
        cache = Cache(build / "cache", read=use_cache, warn=warn)
        specs = _ordered_specs(registry, chosen)
        # read before anything is rendered: a file edited during the build can only make the
        # next build do more, never reuse a report made from older files
        static = static_inputs(chosen=chosen, partial=partial, sources=sources,
                               claims_dir=claims_dir, entries_all=entries_all, root=root)
        result = None
        if use_cache and not failures:
            result = reuse_report(build, specs, cache, static=static, sources=sources,
                                  versions=versions)
        if result is None:
            if remembered:  # something is to be done: the study functions are needed
                registry, failures = discover()
                chosen, partial = select_chapters(requested, registry, claims_dir, entries_all,
                                                  extra=[f[1] for f in failures])
                specs = _ordered_specs(registry, chosen)
                static = static_inputs(chosen=chosen, partial=partial, sources=sources,
                                       claims_dir=claims_dir, entries_all=entries_all,
                                       root=root)
            result = _write_report(build, specs=specs, chosen=chosen, partial=partial,
                                   claims_dir=claims_dir, failures=failures,
                                   entries_all=entries_all, jobs=jobs, cache=cache, warn=warn,
                                   use_cache=use_cache, root=root, progress=progress,
                                   sources=sources, versions=versions, static=static)
        if discovered and not failures and not (remembered and result.unchanged):
            remember_registry(build, registry, sources, versions)
    result.warnings = list(warn.messages)
    result.wall_time = time.perf_counter() - t0
    provenance.write_timings(build, result.timings, result.wall_time, result.unchanged)
    return result


def _write_report(build: Path, *, specs, chosen, partial, claims_dir, failures, entries_all, jobs,
                  cache, warn, use_cache, root, progress, sources, versions,
                  static) -> BuildResult:
    claims = claims_mod.load_chapters(chosen, claims_dir)
    tmp = report_tmp(build)  # first write: an unwritable folder fails before the studies
    try:
        with codegen.use_gen_dir(build / "gen"):
            fig_cache = Cache(build / "cache", read=use_cache, warn=warn)
            result = _build_into(tmp, build, specs=specs, chosen=chosen, partial=partial,
                                 claims=claims, failures=failures, entries_all=entries_all,
                                 jobs=jobs, cache=cache, fig_cache=fig_cache, root=root,
                                 progress=progress, sources=sources, versions=versions,
                                 static=static)
        swap_in(tmp, build)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return result


def _ordered_specs(registry, chosen) -> list:
    return [s for ch in chosen
            for s in sorted(registry.get(ch, []), key=lambda sp: section_key(sp.title))]


def _build_into(tmp: Path, build: Path, *, specs, chosen, partial, claims, failures,
                entries_all, jobs, cache, fig_cache, root, progress, sources, versions,
                static) -> BuildResult:
    """Run the studies and write the whole report into ``tmp`` (files unchanged since the
    previous report are hard links to its files: :func:`keep_unchanged`)."""
    svg = _figure_svg(fig_cache, versions)
    runs = run_studies(specs, cache, jobs=jobs, sources=sources, versions=versions,
                       progress=progress, figure_set=svg,
                       expected=expected_seconds(build, build_dir(None)))
    for module, ch, error, tb in failures:
        if ch is None or ch in chosen:
            name = module.rsplit(".", 1)[-1]
            runs.append(StudyRun(key=f"{ch or '?'}/{name}", chapter=ch or "?", name=name,
                                 title=f"{name} (failed to import)", module=module,
                                 settings={}, error=f"import failed: {error}", traceback=tb))
    # the derivations' quick checks, in this process (cached by the sources they belong to)
    quick = quick_checks.results(Cache(build / "cache", read=fig_cache.read, warn=fig_cache.warn),
                                 sources, versions)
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
                          provenance.provenance(chosen, partial, sources, studies, root,
                                                git=static["git"]))
    summary = ledger.summary(doc)
    render.write_report(tmp, doc=doc, runs=runs, entries=entries, summary=summary,
                        chapters=chosen, claim_chapters={c.id: c.chapter for c in claims},
                        svg=svg, quick_checks=quick)
    n_figures = sum(len((r.output or {}).get("figures", [])) for r in runs)
    files = keep_unchanged(tmp, build / REPORT)
    inputs = report_inputs(static, runs, [_entry_hash(r, cache) for r in runs])
    quick_summary = quick_checks.summary(quick)
    write_manifest(tmp, inputs, files, {"summary": summary, "figures": n_figures,
                                        "quick_checks": quick_summary})
    _link_if_same(tmp / MANIFEST, build / REPORT / MANIFEST)
    return BuildResult(
        report_dir=build / REPORT, chapters=chosen, partial=partial, summary=summary,
        crashed=[{"study": r.key, "error": r.error} for r in runs if r.error],
        studies=len(runs), cache_hits=cache.hits, cache_misses=cache.misses,
        figure_cache_hits=fig_cache.hits,
        timings=provenance.timings(runs, provenance.read_timings(build)),
        quick_checks=quick_summary,
    )


# ---------------------------------------------------------------------------------------------
# warm builds: the remembered registry, the report manifest, unchanged files

#: Format of the remembered registry and of the report manifest (part of their keys).
WARM_FORMAT = 1
MANIFEST = ".pidkit-manifest.json"


@dataclass(frozen=True)
class StudyRecord:
    """A registered study as :func:`known_registry` keeps it: what the report and the cache key
    need, without the function (its module is imported only to run it)."""

    chapter: str
    name: str
    title: str
    module: str
    function: str
    settings: dict

    @property
    def key(self) -> str:
        return f"{self.chapter}/{self.name}"


def _registry_key(sources: str, versions: dict) -> str:
    return sha256_text(canonical_json({"format": FORMAT, "registry": WARM_FORMAT,
                                       "sources": sources, "versions": versions}))


_RECORD_FIELDS = {f.name: (dict if f.name == "settings" else str)
                  for f in dataclasses.fields(StudyRecord)}


def _registry_problem(payload) -> str | None:
    if not isinstance(payload, dict) or set(payload) != {"studies"}:
        return "not a registry"
    if not isinstance(payload["studies"], list) or not payload["studies"]:
        return "no studies"
    for rec in payload["studies"]:
        why = _kinds(rec, _RECORD_FIELDS)
        if why or set(rec) != set(_RECORD_FIELDS):
            return why or "unexpected fields"
    return None


def _quiet_cache(build: Path) -> Cache:
    return Cache(build / "cache", warn=Warnings(lambda line: None))


def known_registry(out, sources: str, versions: dict) -> dict[str, list[StudyRecord]] | None:
    """The registry :func:`discover` found for these sources and library versions, from the
    build folder's cache (:func:`remember_registry`), or ``None``.  The registry is a function
    of the study modules and what they import -- the sources the digest covers -- and of the
    libraries, exactly as a study's cached result is."""
    if out is not None and os.fspath(out) == "":
        return None
    folder = build_dir(out)
    if not (folder / "cache").is_dir():
        return None
    payload = _quiet_cache(folder).load(_registry_key(sources, versions),
                                        check=_registry_problem)
    if payload is None:
        return None
    registry: dict[str, list[StudyRecord]] = {}
    for rec in payload["studies"]:
        registry.setdefault(rec["chapter"], []).append(StudyRecord(**rec))
    return registry


def remember_registry(build: Path, registry: dict, sources: str, versions: dict) -> None:
    """Keep the discovered ``registry`` for :func:`known_registry` (a build without import
    failures only; a cache that cannot be written just means the next build discovers)."""
    records = [{"chapter": s.chapter, "name": s.name, "title": s.title, "module": s.module,
                "function": getattr(s.func, "__name__", ""),
                "settings": study_mod.jsonable(s.settings)}
               for specs in registry.values() for s in specs if hasattr(s, "func")]
    if records:
        _quiet_cache(build).store(_registry_key(sources, versions), {"studies": records})


def _renderer_digest() -> str:
    """sha256 over every file of ``reports/`` outside ``reports/studies`` (code, templates,
    static files, data, the default claims): what turns study results into the report."""
    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for p in sorted(here.rglob("*"), key=lambda q: q.relative_to(here).as_posix()):
        rel = p.relative_to(here).as_posix()
        if "__pycache__" in p.parts or rel.startswith("studies/") or not p.is_file():
            continue
        h.update(rel.encode("utf-8") + b"\0" + hashlib.sha256(p.read_bytes()).digest())
    return h.hexdigest()


def _version(name: str) -> str:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "absent"


def static_inputs(*, chosen, partial, sources, claims_dir, entries_all, root) -> dict:
    """What the report is made from besides the studies' results (see :func:`report_inputs`);
    ``git`` is also the ledger's provenance (one ``git`` call per build, and the two agree)."""
    claims = claims_mod.claim_files(claims_dir)
    return {
        "format": WARM_FORMAT,
        "chapters": list(chosen),
        "partial": bool(partial),
        "sources": sources,
        "versions": {**provenance.versions(), "markupsafe": _version("markupsafe")},
        "git": provenance.git_state(root),
        "renderer": _renderer_digest(),
        "claims": {ch: hashlib.sha256(p.read_bytes()).hexdigest() for ch, p in claims.items()},
        "catalogue": sha256_text(canonical_json([dataclasses.astuple(e) for e in entries_all])),
    }


def report_inputs(static: dict, runs, entry_hashes) -> str:
    """The fingerprint (sha256) of everything the report folder is made from:
    :func:`static_inputs` (chapters, the source digest, the library versions of the ledger and
    of the renderer -- jinja2, markupsafe, matplotlib --, the git state, the renderer's files
    (:func:`_renderer_digest`), the claims files, the catalogue) and per study its key, cache
    key, cache entry hash (``None`` when it has no entry: such a fingerprint is never matched),
    title, module and function."""
    return sha256_text(canonical_json({
        **static,
        "studies": [[r.key, r.cache_key, h, r.title, r.module, r.function]
                    for r, h in zip(runs, entry_hashes, strict=True)],
    }))


def _entry_hash(run: StudyRun, cache: Cache) -> str | None:
    """The cache entry hash of ``run``'s result -- what the cache recorded, else (the entry
    could not be written) computed from the result, so the manifest does not depend on the
    state of the cache; ``None`` for a study without a result."""
    if run.output is None or not run.cache_key:
        return None
    found = cache.hashes.get(run.cache_key)
    return found if found is not None else entry_hash(run.cache_key, canonical_json(run.output))


def _file_hashes(folder: Path) -> dict[str, str] | None:
    """{relative path: sha256} of the regular files under ``folder`` but the manifest, or
    ``None`` when it holds anything else (a symlink, a special file)."""
    out = {}
    for p in sorted(folder.rglob("*")):
        st = p.lstat()
        if stat.S_ISDIR(st.st_mode):
            continue
        if not stat.S_ISREG(st.st_mode):
            return None
        rel = p.relative_to(folder).as_posix()
        if rel != MANIFEST:
            out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def write_manifest(folder: Path, inputs: str, files: dict, result: dict) -> None:
    """``folder/.pidkit-manifest.json``: the inputs' fingerprint, the file hashes and the
    (reproducible) summary of the build that wrote the report."""
    text = json.dumps({"format": WARM_FORMAT, "inputs": inputs, "files": files,
                       "result": result}, sort_keys=True, indent=1, ensure_ascii=False)
    (folder / MANIFEST).write_text(text + "\n", encoding="utf-8")


def _read_manifest(report: Path) -> dict | None:
    try:
        data = json.loads(codegen.read_regular_file(report / MANIFEST, 64 << 20))
    except (OSError, ValueError):
        return None
    if (not isinstance(data, dict) or data.get("format") != WARM_FORMAT
            or set(data) != {"format", "inputs", "files", "result"}
            or not isinstance(data["files"], dict) or not isinstance(data["result"], dict)
            or not isinstance(data["result"].get("summary"), dict)):
        return None
    return data


def reuse_report(build: Path, specs, cache: Cache, *, static: dict, sources: str,
                 versions: dict) -> BuildResult | None:
    """The result of a build that leaves the report as it is, or ``None`` (something to do).

    The report is reused when every study has a verified cache entry (:meth:`Cache.probe`),
    the fingerprint of the inputs (:func:`report_inputs`) equals the manifest's, and every file
    of the report still has its recorded hash (nothing edited, added or removed)."""
    report = build / REPORT
    manifest = _read_manifest(report)
    if manifest is None:
        return None
    runs, hashes = [], []
    for s in specs:
        t0 = time.perf_counter()
        settings = s.settings if isinstance(s, StudyRecord) else study_mod.jsonable(s.settings)
        run = StudyRun(key=s.key, chapter=s.chapter, name=s.name, title=s.title,
                       module=s.module, settings=settings, cached=True,
                       function=s.function if isinstance(s, StudyRecord)
                       else getattr(s.func, "__name__", ""),
                       cache_key=study_key_json(s.key, settings, sources, versions))
        h = cache.probe(run.cache_key)
        if h is None:
            return None
        run.seconds = time.perf_counter() - t0
        runs.append(run)
        hashes.append(h)
    inputs = report_inputs(static, runs, hashes)
    if inputs != manifest["inputs"] or _file_hashes(report) != manifest["files"]:
        return None
    cache.hits += len(runs)
    cache.hashes.update({r.cache_key: h for r, h in zip(runs, hashes, strict=True)})
    result = manifest["result"]
    return BuildResult(
        report_dir=report, chapters=list(static["chapters"]), partial=static["partial"],
        summary=result["summary"],
        studies=len(runs), cache_hits=len(runs), figure_cache_hits=int(result.get("figures", 0)),
        timings=provenance.timings(runs, provenance.read_timings(build)), unchanged=True,
        quick_checks=quick_checks.summary_of_manifest(result.get("quick_checks")))


def keep_unchanged(tmp: Path, old: Path) -> dict[str, str]:
    """Hash every file of the new report in ``tmp``; a file whose bytes and mode equal the
    previous report's file at the same path (``old``) is replaced by a hard link to that file,
    so an unchanged page, table or figure keeps its inode and mtime (the previous report is
    only read; where hard links are refused the new file stays).  {relative path: sha256}."""
    files = {}
    for p in sorted(tmp.rglob("*")):
        st = p.lstat()
        if not stat.S_ISREG(st.st_mode):
            continue
        rel = p.relative_to(tmp).as_posix()
        data = p.read_bytes()
        files[rel] = hashlib.sha256(data).hexdigest()
        _link_if_same(p, old / rel, data)
    return files


def _link_if_same(new: Path, old: Path, data: bytes | None = None) -> None:
    """Replace the file ``new`` by a hard link to ``old`` when ``old`` is a regular file with
    the same bytes and mode (``data``: ``new``'s bytes, if read already)."""
    try:
        st, st_old = new.lstat(), old.lstat()
    except OSError:
        return
    if (not stat.S_ISREG(st_old.st_mode) or st_old.st_size != st.st_size
            or stat.S_IMODE(st_old.st_mode) != stat.S_IMODE(st.st_mode)
            or old.read_bytes() != (new.read_bytes() if data is None else data)):
        return
    link = new.with_name(f".{new.name}.{secrets.token_hex(4)}.link")
    try:
        os.link(old, link)
        os.replace(link, new)
    except OSError:
        with contextlib.suppress(OSError):
            link.unlink()


def read_ledger(out: str | Path | None = None) -> dict:
    """The ``ledger.json`` of the last build (InputError when there is none)."""
    path = build_dir(out) / REPORT / "ledger.json"
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"no build found ({path} is missing): run 'pidkit build' first") from None
    except ValueError as exc:
        raise InputError(f"{path} is not valid JSON ({exc}): run 'pidkit build' again") from None
