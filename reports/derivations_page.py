"""The report's "Derivations and their checks" page (issue 16 item 6).

Every public function of a derivation module of ``derive/`` declares the numeric check that
verifies it (:mod:`derive.checks`): the tests that compare it with an independent numeric
computation, or a study computation, and the thesis equations it implements.  This page lists
them by module.  What the last result of each check is: a test's is the test suite's
(``make test``: the build does not run pytest); a study check's is the study's run in this very
build (ran, or crashed), linked to its provenance entry.
"""

from __future__ import annotations

from collections import Counter

from reports.pages import study_anchor
from reports.render import html_id

__all__ = ["derivations_view"]



def derivations_view(study_errors: dict[str, str | None]) -> dict:
    """The page's view: modules in order, each with its functions (equations, checks, reason),
    the counts, and a table of contents.  ``study_errors`` maps a study key of this build to its
    error (``None`` when it ran)."""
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
        modules.setdefault(r["module"], []).append({
            "function": r["function"], "id": html_id(f"{r['module']}.{r['function']}"),
            "status": r["status"], "status_class": r["status"].replace(" ", "-"),
            "equations": r["equations"], "checks": items, "reason": r["reason"]})
    counts = Counter(r["status"] for r in rows)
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
            "toc": toc}
