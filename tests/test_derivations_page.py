"""The report's "Derivations and their checks" page (reports/derivations_page.py)."""

from __future__ import annotations

import html

from derive import checks
from reports import render
from reports.derivations_page import derivations_view


def _render(view: dict) -> str:
    env = render.environment()
    common = {"chapters": [], "partial": False, "summary": {},
              "provenance": {"git": "0123abc", "git_dirty": False},
              "thesis": {"title": "T", "author": "A", "institution": "I", "year": 2000},
              "katex": {}, "has_math": False}
    return env.get_template("derivations.html").render(
        page_title="Derivations and their checks", d=view, **common, toc=view["toc"])


def test_every_registered_function_is_listed_with_its_checks():
    rows = checks.registry()
    view = derivations_view({"ch5/mass": None, "ch2/rules": None})
    listed = [(m["name"], f["function"]) for m in view["modules"] for f in m["functions"]]
    assert listed == [(r["module"], r["function"]) for r in rows]
    assert view["n_functions"] == len(rows)
    assert view["n_checked"] + view["n_not_derivation"] + view["n_unchecked"] == len(rows)
    page = html.unescape(_render(view))
    for r in rows:
        assert f'id="{render.html_id(r["module"] + "." + r["function"])}"' in page
        for c in r["checks"]:
            if c["kind"] == "test":  # the test's name, then its file
                path, _, name = c["id"].partition("::")
                assert f"<code>{name}</code> <span class=\"note\">{path}</span>" in page, c
            else:
                assert c["id"] in page, c
        if r["reason"]:
            assert r["reason"] in page
        for e in r["equations"]:
            assert f"({e})" in page


def test_study_checks_link_to_their_provenance_and_say_how_they_ran():
    view = derivations_view({"ch5/mass": "ValueError: boom"})
    items = [c for m in view["modules"] for f in m["functions"] for c in f["checks"]
             if c["kind"] == "study"]
    assert items, "the registry declares study checks (ch5/mass, ch2/rules)"
    mass = next(c for c in items if c["id"] == "ch5/mass")
    assert mass["href"] == "provenance.html#study-ch5-mass"
    assert mass["result"] == "crashed in this build: ValueError: boom"
    rules = next(c for c in items if c["id"] == "ch2/rules")
    assert rules["href"] == "" and rules["result"] == "not in this build"
    assert all(c["result"] == "run by make test" for m in view["modules"]
               for f in m["functions"] for c in f["checks"] if c["kind"] == "test")
