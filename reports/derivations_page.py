"""The report's "Derivations and their checks" page (issue 16 item 6).

Every public function of a derivation module of ``derive/`` declares the numeric check that
verifies it (:mod:`derive.checks`): the tests that compare it with an independent numeric
computation, or a study computation, and the thesis equations it implements.  This page lists
them by module, with the last result of each derivation's check:

- a derivation with a quick check (:mod:`reports.quick_checks`) shows the result of that check
  as this build ran it (or took it from the cache for the same sources: the result records the
  source digest it belongs to, never a time): passed or failed, the difference and the
  tolerance;
- otherwise its checks are not run by the build: a test's result is the test suite's
  (``make test``), a study check's is the study's run in this very build (ran, or crashed),
  linked to its provenance entry.
"""

from __future__ import annotations

from collections import Counter

from reports.pages import study_anchor
from reports.render import html_id

__all__ = ["derivations_view", "last_result"]


def _number(x: float) -> str:
    return "0" if x == 0 else f"{x:.2g}".replace("e-0", "e-").replace("e+0", "e+")


def last_result(key: str, status: str, items: list[dict], quick: dict | None) -> dict:
    """The "last result" of the derivation ``key`` (``module.function``): ``{"state"``
    (``passed``, ``failed``, ``not run``, ``none``), ``"text"}``.  ``items`` are its checks as
    the view lists them, ``quick`` the build's quick-check result (``None``: none ran)."""
    found = (quick or {}).get("results", {}).get(key)
    if found is not None:
        if found["error"]:
            detail = found["error"]
        else:
            op = "≤" if found["status"] == "passed" else ">"
            detail = (f"difference {_number(found['difference'])} {op} tolerance "
                      f"{_number(found['tolerance'])}")
        return {"state": found["status"],
                "text": f"quick check of this build: {detail}",
                "compares": found["compares"]}
    if status != "checked":
        return {"state": "none", "text": "", "compares": ""}
    why = []
    tests = [c for c in items if c["kind"] == "test"]
    studies = [c for c in items if c["kind"] == "study"]
    if tests:
        why.append("checked by " + ("its test" if len(tests) == 1 else f"its {len(tests)} tests")
                   + " in make test")
    for c in studies:
        why.append(f"a study check: the values of {c['id']} ({c['result']})")
    return {"state": "not run", "text": "; ".join(why),
            "compares": ""}


def derivations_view(study_errors: dict[str, str | None], quick: dict | None = None) -> dict:
    """The page's view: modules in order, each with its functions (equations, checks, reason,
    last result), the counts, and a table of contents.  ``study_errors`` maps a study key of
    this build to its error (``None`` when it ran); ``quick`` is the build's quick-check result
    (:func:`reports.quick_checks.results`; ``None``: none ran)."""
    from derive import checks  # noqa: PLC0415 (imports the derivation modules: SymPy)

    rows = checks.registry()
    modules: dict[str, list[dict]] = {}
    for r in rows:
        items = []
        for c in r["checks"]:
            if c["kind"] == "test":
                path, _, name = c["id"].partition("::")
                items.append({"kind": "test", "id": c["id"], "file": path, "name": name,
                              "result": "run by make test"})
            else:
                key = c["id"]
                ran = key in study_errors
                err = study_errors.get(key)
                items.append({"kind": "study", "id": key, "what": c.get("compares", ""),
                              "href": f"provenance.html#{study_anchor(key)}" if ran else "",
                              "result": ("not in this build" if not ran else
                                         "ran in this build" if err is None else
                                         f"crashed in this build: {err}")})
        key = f"{r['module']}.{r['function']}"
        modules.setdefault(r["module"], []).append({
            "function": r["function"], "id": html_id(key),
            "status": r["status"], "status_class": r["status"].replace(" ", "-"),
            "equations": r["equations"], "checks": items, "reason": r["reason"],
            "last": last_result(key, r["status"], items, quick)})
    counts = Counter(r["status"] for r in rows)
    states = Counter(f["last"]["state"] for fs in modules.values() for f in fs)
    failed = [f"{m}.{f['function']}" for m, fs in modules.items() for f in fs
              if f["last"]["state"] == "failed"]
    kinds = Counter(c["kind"] for r in rows for c in r["checks"])
    view_modules = [{"name": m, "id": html_id(m), "functions": fs,
                     "n_checked": sum(f["status"] == "checked" for f in fs)}
                    for m, fs in modules.items()]
    toc = [{"anchor": "derivations-summary", "title": "Summary", "children": []},
           {"anchor": "derivations-modules", "title": "Modules", "children": [
               {"anchor": m["id"], "title": m["name"]} for m in view_modules]}]
    return {"modules": view_modules, "n_functions": len(rows),
            "n_checked": counts["checked"], "n_not_derivation": counts["not a derivation"],
            "n_unchecked": counts["unchecked"] + counts["missing"], "n_test_checks": kinds["test"],
            "n_study_checks": kinds["study"],
            "n_tests": len({c["id"] for r in rows for c in r["checks"] if c["kind"] == "test"}),
            "quick": {"ran": quick is not None, "sources": (quick or {}).get("sources", ""),
                      "n": states["passed"] + states["failed"], "n_passed": states["passed"],
                      "n_failed": states["failed"], "failed": failed,
                      "failed_ids": [html_id(k) for k in failed],
                      "n_not_run": states["not run"]},
            "toc": toc}
