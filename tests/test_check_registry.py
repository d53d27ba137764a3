"""The cross-check registry (:mod:`derive.checks`, issue 16 item 6), checked on the source.

- every public function of every derivation module carries a declaration: numeric checks, "not
  a derivation" with a reason, or "unchecked" (allowed only on :data:`UNCHECKED_ALLOWED`);
- every referenced test exists (the test file parsed with :mod:`ast`: the function, or the
  method of a class, by its base name so parametrised ids count), and its file imports the
  derivation's module and names the function (an import or an attribute), so a check cannot
  point at an unrelated test;
- every referenced study is registered (``@study("ch5", "robust", ...)`` in
  ``reports/studies/``) and its module names the function;
- equation numbers look like thesis numbers ("3.19", "5.112", "B.1");
- the mechanism itself catches a missing declaration (a synthetic module) and leaves the
  decorated function unchanged.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import json
import pkgutil
import types
from functools import cache
from pathlib import Path

import pytest

import derive
import derive.models
from derive import checks

ROOT = Path(__file__).resolve().parents[1]

#: Derivations declared ``unchecked`` that the meta-test tolerates, each with why (keep short).
UNCHECKED_ALLOWED: dict[str, str] = {
}


def _rows():
    return checks.registry()


@cache
def _tree(path: str) -> ast.Module:
    return ast.parse((ROOT / path).read_text(), filename=path)


def _test_names(path: str) -> set[str]:
    """``name`` and ``Class::name`` of every test function of a test file."""
    names = set()
    for node in _tree(path).body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            names.add(node.name)
        elif isinstance(node, ast.ClassDef):
            names |= {f"{node.name}::{m.name}" for m in node.body
                      if isinstance(m, ast.FunctionDef | ast.AsyncFunctionDef)}
    return names


def _mentions(tree: ast.Module, module: str, function: str) -> tuple[bool, bool]:
    """(the source imports ``module``, the source names ``function``)."""
    parent, _, last = module.rpartition(".")
    imports = names = False
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imports |= any(a.name == module for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            if node.module == module:
                imports = True
                names |= any(a.name == function for a in node.names)
            elif node.module == parent and any(a.name == last for a in node.names):
                imports = True
        elif isinstance(node, ast.Attribute) and node.attr == function:
            names = True
        elif isinstance(node, ast.Name) and node.id == function:
            names = True
    return imports, names


@cache
def _studies() -> dict[str, str]:
    """``{"ch5/robust": "reports/studies/ch5_robust.py"}`` from the ``@study(...)`` calls."""
    found = {}
    for path in sorted((ROOT / "reports" / "studies").glob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        tree = _tree(rel)
        consts = {t.id: n.value.value for n in tree.body if isinstance(n, ast.Assign)
                  for t in n.targets if isinstance(t, ast.Name)
                  and isinstance(n.value, ast.Constant)}
        for node in ast.walk(tree):
            if (isinstance(node, ast.Call) and getattr(node.func, "id", None) == "study"
                    and len(node.args) >= 2):
                chapter, name = node.args[:2]
                chapter = (chapter.value if isinstance(chapter, ast.Constant)
                           else consts.get(getattr(chapter, "id", None)))
                if isinstance(name, ast.Constant):
                    found[f"{chapter}/{name.value}"] = rel
    return found


def test_every_derive_module_is_a_derivation_module_or_infrastructure():
    names = {f"derive.{m.name}" for m in pkgutil.iter_modules(derive.__path__)
             if not m.ispkg}
    names |= {f"derive.models.{m.name}" for m in pkgutil.iter_modules(derive.models.__path__)}
    assert names == set(checks.MODULES) | set(checks.INFRASTRUCTURE)
    assert not set(checks.MODULES) & set(checks.INFRASTRUCTURE)


def test_every_public_function_is_declared():
    missing = [f"{r['module']}.{r['function']}" for r in _rows() if r["status"] == "missing"]
    assert not missing, f"public functions without a check declaration: {missing}"


def test_unchecked_derivations_are_on_the_allow_list():
    unchecked = {f"{r['module']}.{r['function']}" for r in _rows() if r["status"] == "unchecked"}
    assert unchecked <= set(UNCHECKED_ALLOWED), sorted(unchecked - set(UNCHECKED_ALLOWED))
    assert set(UNCHECKED_ALLOWED) <= unchecked, "stale allow-list entries"


def test_declarations_are_well_formed():
    for r in _rows():
        where = f"{r['module']}.{r['function']}"
        if r["status"] == "checked":
            assert r["checks"], where
        else:
            assert not r["checks"] and r["reason"].strip(), where
        for eq in r["equations"]:
            assert checks.EQUATION_PATTERN.match(eq), (where, eq)
        assert len(set(r["equations"])) == len(r["equations"]), where


def test_referenced_tests_exist_and_name_the_function():
    bad = []
    for r in _rows():
        for c in r["checks"]:
            if c["kind"] != "test":
                continue
            path, _, name = c["id"].partition("::")
            where = f"{r['module']}.{r['function']} -> {c['id']}"
            if not (ROOT / path).is_file():
                bad.append(f"{where}: no such file")
                continue
            if name.split("[")[0] not in _test_names(path):
                bad.append(f"{where}: no such test")
            imports, names = _mentions(_tree(path), r["module"], r["function"])
            if not (imports and names):
                bad.append(f"{where}: the test file does not "
                           f"{'import ' + r['module'] if not imports else 'name the function'}")
    assert not bad, "\n".join(bad)


def test_referenced_studies_exist_and_name_the_function():
    studies = _studies()
    assert "ch5/robust" in studies and "ch3/solar-tracker" in studies  # the parser works
    bad = []
    for r in _rows():
        for c in r["checks"]:
            if c["kind"] != "study":
                continue
            where = f"{r['module']}.{r['function']} -> {c['id']}"
            if c["id"] not in studies:
                bad.append(f"{where}: no such study")
                continue
            imports, names = _mentions(_tree(studies[c["id"]]), r["module"], r["function"])
            if not (imports and names):
                bad.append(f"{where}: the study does not use the function")
            assert c["compares"].strip(), where
    assert not bad, "\n".join(bad)


def test_registry_is_sorted_json_and_deterministic():
    rows = _rows()
    assert rows == sorted(rows, key=lambda r: (r["module"], r["function"]))
    assert json.loads(json.dumps(rows)) == rows
    assert checks.registry() == rows
    keys = {"module", "function", "status", "equations", "checks", "reason"}
    assert all(set(r) == keys for r in rows)
    assert {r["status"] for r in rows} <= {"checked", "not a derivation", "unchecked"}


def test_the_mechanism_catches_a_missing_declaration():
    """A synthetic module: one declared function, one helper, one undeclared function."""
    mod = types.ModuleType("derive_synthetic_for_the_registry_test")
    exec(
        "def derived(x):\n    '''(3.19).'''\n    return x + 1\n"
        "def helper(x):\n    return x\n"
        "def forgotten(x):\n    return 2 * x\n"
        "__all__ = ['derived', 'helper', 'forgotten', 'CONSTANT']\nCONSTANT = 1\n",
        mod.__dict__)
    before = (mod.derived, inspect.signature(mod.derived), mod.derived.__doc__)
    mod.derived = checks.verified_by("tests/test_routh.py::test_all_small_polynomials",
                                     equations=("3.19",))(mod.derived)
    mod.helper = checks.not_derivation("a helper")(mod.helper)
    assert (mod.derived, inspect.signature(mod.derived), mod.derived.__doc__) == before
    assert mod.derived(1) == 2
    assert checks.public_functions(mod) == ["derived", "forgotten", "helper"]
    assert checks.missing(mod) == ["forgotten"]
    assert checks.declaration(mod.derived)["equations"] == ["3.19"]
    with pytest.raises(ValueError, match="declared twice"):
        checks.not_derivation("again")(mod.helper)


@pytest.mark.parametrize("bad", [
    lambda: checks.verified_by(),
    lambda: checks.verified_by("test_routh.py::test_x"),
    lambda: checks.verified_by("tests/test_routh.py::test_x", equations=("3.19a",)),
    lambda: checks.verified_by("tests/test_routh.py::test_x", equations=("(3.19)",)),
    lambda: checks.not_derivation(" "),
    lambda: checks.unchecked(""),
    lambda: checks.study("robust", "x"),
    lambda: checks.study("ch5/robust", " "),
])
def test_malformed_declarations_are_refused(bad):
    with pytest.raises(ValueError):
        bad()


def test_equation_pattern():
    good = ["3.19", "5.112", "B.1", "A.11", "6.9"]
    bad = ["3", "3.", "3.019", "(3.19)", "b.1", "3.19a", "10.1.2", "0.1"]
    assert all(checks.EQUATION_PATTERN.match(x) for x in good)
    assert not any(checks.EQUATION_PATTERN.match(x) for x in bad)


def test_checks_module_imports_no_sympy():
    """derive.checks is standard library only: importing it (and declaring) costs nothing."""
    tree = _tree("derive/checks.py")
    heads = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import)
             for a in n.names}
    heads |= {n.module.split(".")[0] for n in ast.walk(tree)
              if isinstance(n, ast.ImportFrom) and n.module}
    assert heads <= {"__future__", "importlib", "re", "collections", "dataclasses"}
    importlib.import_module("derive.checks")
