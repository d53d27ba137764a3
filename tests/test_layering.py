"""The layering of the design card, checked on the source (issue 16 item 1).

- ``derive/`` imports SymPy, the standard library, ``platformdirs`` (the default folder of
  generated code) and ``derive`` itself: never numpy, scipy, python-control, matplotlib,
  ``numeric``, ``reports`` or ``gui``;
- ``numeric/`` never imports ``reports`` or ``gui``;
- a study (``reports/studies/*.py``) never imports another study: shared models and data live
  in ``derive``/``numeric``/``reports.data``, not in a study module;
- ``lambdify`` is called nowhere but ``derive/codegen.py`` (every numeric function built from a
  SymPy formula goes through the code generator).

Every import is found, also those inside functions (:mod:`ast`, not a regular expression), and
each rule is tested on a hand-written violation so the checker itself cannot pass vacuously.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

DERIVE_ALLOWED = {"sympy", "derive", "platformdirs", "mpmath", "__future__"}
NUMERIC_FORBIDDEN = {"reports", "gui"}


def imports(tree: ast.AST, module: str) -> list[tuple[int, str]]:
    """``(line, absolute dotted name)`` of every import in ``tree`` (``module`` resolves the
    relative ones)."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")[: -node.level]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            found.append((node.lineno, name))
            # ``from reports.studies import ch5_robust`` imports a study too
            found += [(node.lineno, f"{name}.{a.name}") for a in node.names]
    return found


def lambdify_calls(tree: ast.AST) -> list[int]:
    """Lines that name ``lambdify`` (``sympy.lambdify(...)``, ``from sympy import lambdify``)."""
    lines = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and node.attr == "lambdify":
            lines.append(node.lineno)
        elif isinstance(node, ast.Name) and node.id == "lambdify":
            lines.append(node.lineno)
        elif isinstance(node, ast.ImportFrom) and any(a.name == "lambdify" for a in node.names):
            lines.append(node.lineno)
    return lines


def violations(path: str, source: str) -> list[str]:
    """The rule violations of one source file (``path`` relative to the project root)."""
    module = path[:-3].replace("/", ".").removesuffix(".__init__")
    tree = ast.parse(source, filename=path)
    top = path.split("/", 1)[0]
    out: list[str] = []
    for line, name in imports(tree, module):
        head = name.split(".", 1)[0]
        if top == "derive" and head not in DERIVE_ALLOWED and head not in sys.stdlib_module_names:
            out.append(f"{path}:{line}: derive/ imports {name}")
        if top == "numeric" and head in NUMERIC_FORBIDDEN:
            out.append(f"{path}:{line}: numeric/ imports {name}")
        if (path.startswith("reports/studies/") and name.startswith("reports.studies.")
                and name.split(".")[2] != module.split(".")[-1]
                and not name.endswith(".study")):
            study = ".".join(name.split(".")[:3])
            line_text = f"{path}:{line}: a study imports another study, {study}"
            if line_text not in out:
                out.append(line_text)
    if path != "derive/codegen.py":
        out += [f"{path}:{line}: lambdify outside derive/codegen.py" for line in
                lambdify_calls(tree)]
    return out


def project_sources() -> list[str]:
    files = []
    for top in ("derive", "numeric", "reports", "gui"):
        files += [p.relative_to(ROOT).as_posix() for p in (ROOT / top).rglob("*.py")]
    return sorted(files)


def test_the_project_follows_the_layering():
    found = []
    for path in project_sources():
        found += violations(path, (ROOT / path).read_text(encoding="utf-8"))
    assert not found, "\n".join(found)


def test_the_sources_are_found():
    files = project_sources()
    assert "derive/codegen.py" in files and "reports/pipeline.py" in files
    assert sum(f.startswith("reports/studies/") for f in files) >= 10


@pytest.mark.parametrize(("path", "source", "expected"), [
    ("derive/x.py", "import numpy as np\n", "derive/ imports numpy"),
    ("derive/x.py", "def f():\n    from scipy import linalg\n", "derive/ imports scipy"),
    ("derive/x.py", "from numeric.simulate import PID\n", "derive/ imports numeric.simulate"),
    ("derive/models/x.py", "from ...reports import ledger\n", "derive/ imports reports"),
    ("derive/x.py", "import control\n", "derive/ imports control"),
    ("numeric/x.py", "from reports.pipeline import build\n", "numeric/ imports reports"),
    ("numeric/x.py", "def f():\n    import gui.app\n", "numeric/ imports gui.app"),
    ("reports/studies/ch5_a.py", "from reports.studies.ch5_b import GAINS\n",
     "a study imports another study, reports.studies.ch5_b"),
    ("reports/studies/ch5_a.py", "from reports.studies import ch5_b as b\n",
     "a study imports another study, reports.studies.ch5_b"),
    ("reports/studies/ch5_a.py", "from . import ch5_b\n",
     "a study imports another study, reports.studies.ch5_b"),
    ("numeric/x.py", "import sympy\nf = sympy.lambdify(x, y)\n", "lambdify outside"),
    ("reports/x.py", "from sympy import lambdify\n", "lambdify outside"),
])
def test_each_rule_catches_a_violation(path, source, expected):
    assert any(expected in v for v in violations(path, source)), violations(path, source)


@pytest.mark.parametrize(("path", "source"), [
    ("derive/x.py", "import sympy\nimport math\nfrom derive.errors import InputError\n"),
    ("derive/x.py", "from . import routh\nfrom .models import cips\n"),
    ("numeric/x.py", "import numpy\nfrom derive import routh\n"),
    ("reports/studies/ch5_a.py", "from reports.study import study\nfrom reports import content\n"),
    ("derive/codegen.py", "import sympy\nf = sympy.lambdify(x, y)\n"),
])
def test_allowed_imports_pass(path, source):
    assert violations(path, source) == []
