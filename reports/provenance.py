"""Provenance of a build: git commit, library versions, input hashes and settings per study.

Goes into ``ledger.json`` (``provenance``) and the report's provenance page.  Deterministic: no
timestamps, no host names; the same tree and libraries give the same bytes.  Git is only read
(``rev-parse``, ``status`` with optional locks off); without git the commit is ``"unknown"``.

Per-study wall times are provenance too, but not reproducible (they depend on the machine and
its load), so they are kept out of the report folder, whose files two builds must write
byte-identically: :func:`timings` / :func:`write_timings` put them in
``<build folder>/timings.json`` (beside ``report/`` and ``cache/``), ``pidkit build`` prints
them in its summary and ``--json`` output.  For a result taken from the cache the time of the
run that computed it is carried over from the previous ``timings.json`` while its cache key
is the same.
"""

from __future__ import annotations

import json
import os
import subprocess
from importlib import metadata
from pathlib import Path

from reports.cache import ROOT, atomic_write_text, library_versions

#: The file of per-study wall times in the build folder (not reproducible; not in the report).
TIMINGS = "timings.json"


def _git(root: Path, *args: str) -> str | None:
    env = dict(os.environ, GIT_OPTIONAL_LOCKS="0")
    try:
        r = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True,
                           timeout=10, env=env, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return r.stdout.strip() if r.returncode == 0 else None


def git_state(root: str | Path = ROOT) -> dict:
    """``{"git": <sha or "unknown">, "git_dirty": bool | None}`` (tracked files only)."""
    root = Path(root)
    sha = _git(root, "rev-parse", "HEAD")
    if not sha:
        return {"git": "unknown", "git_dirty": None}
    status = _git(root, "status", "--porcelain", "--untracked-files=no")
    return {"git": sha, "git_dirty": None if status is None else bool(status)}


def versions() -> dict[str, str]:
    """Library versions of the build: the cache-key libraries plus jinja2 and pidkit."""
    out = library_versions()
    for name in ("jinja2", "pidkit"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "absent"
    return out


def provenance(chapters: list[str], partial: bool, sources: str, studies: dict[str, dict],
               root: str | Path = ROOT, git: dict | None = None) -> dict:
    """The ``provenance`` object of ``ledger.json``.

    ``studies``: study key -> ``{"cache_key", "title", "module", "settings", "status"}``;
    ``git``: :func:`git_state` when the caller has it already.
    """
    return {
        **(git if git is not None else git_state(root)),
        "versions": versions(),
        "chapters": list(chapters),
        "partial": bool(partial),
        "sources": sources,
        "studies": studies,
    }


def timings(runs, previous: dict | None = None) -> list[dict]:
    """Per study (``runs``: :class:`reports.pipeline.StudyRun`): ``{"study", "cache_key",
    "cached", "crashed", "seconds", "computed_seconds"}`` -- ``seconds`` is this build's time
    for the study (the cache load for a cached result), ``computed_seconds`` the time of the
    run that computed the result in use (this run, or for a cached result the previous
    ``timings.json``'s entry with the same cache key; ``None`` when unknown)."""
    before = (previous or {}).get("studies", {})
    out = []
    for r in runs:
        if r.error:
            computed = None
        elif not r.cached:
            computed = round(r.seconds, 3)
        else:
            old = before.get(r.key) if isinstance(before, dict) else None
            computed = (old.get("computed_seconds") if isinstance(old, dict)
                        and old.get("cache_key") == r.cache_key else None)
        out.append({"study": r.key, "cache_key": r.cache_key, "cached": bool(r.cached),
                    "crashed": bool(r.error), "seconds": round(r.seconds, 3),
                    "computed_seconds": computed})
    return out


def read_timings(build: str | Path) -> dict:
    """The previous build's ``timings.json`` (``{}`` when there is none or it is unreadable)."""
    try:
        data = json.loads((Path(build) / TIMINGS).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def write_timings(build: str | Path, rows: list[dict], wall_time: float,
                  unchanged: bool) -> None:
    """Write ``<build>/timings.json``: the build's wall time, whether the report was left as it
    was, and :func:`timings` by study.  Not reproducible by nature, so outside the report; a
    folder that cannot take it costs nothing (the report is written already)."""
    text = json.dumps({
        "note": "wall times of the last pidkit build (seconds); they depend on the machine and "
                "its load, so they are not part of the reproducible report",
        "wall_time": round(wall_time, 3),
        "report_unchanged": bool(unchanged),
        "studies": {r["study"]: {k: v for k, v in r.items() if k != "study"} for r in rows},
    }, indent=1, sort_keys=True)
    try:
        atomic_write_text(Path(build) / TIMINGS, text + "\n")
    except OSError:
        pass
