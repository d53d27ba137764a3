"""The public API documents itself (issue 16 item 7), after python-control's
``control/tests/docstrings_test.py``.

**What is public.** The public modules are every module of :mod:`derive`, :mod:`derive.models`,
:mod:`numeric` and :mod:`numeric.models` whose name has no leading underscore, plus the two
:mod:`reports` modules whose functions the package re-exports (``reports.build``,
``reports.build_report``).  A module's public API is its ``__all__`` (``docs/architecture.md``,
"Packages and imports"); of it, the *public functions* are the functions defined in that module
(``functools.lru_cache`` wrappers included, through ``__wrapped__``), and the *public classes*
the classes defined there, with their public methods (defined in the class body, no leading
underscore; static and class methods included, properties and dataclass-generated methods not).

**The rule** (numpydoc, strict):

- every public module has a module docstring; every public function, class and method has a
  docstring;
- every parameter of a public function or method's signature, except ``self``/``cls``, is
  documented in its numpydoc ``Parameters`` section by a line ``name : type`` (several names may
  share a line: ``a, b : float``).  ``*args`` is documented as ``*args``; ``**kwargs`` as
  ``**kwargs`` or by each keyword the function reads from it (``kwargs["x"]``,
  ``kwargs.get("x")``, ``kwargs.pop("x")``), as python-control does.  A mention in the prose
  does not count;
- the ``Parameters`` section names no parameter the signature does not have (a stale entry);
- a function without parameters needs no ``Parameters`` section.

:data:`PENDING` lists the modules other helpers are rewriting now: the rule is not applied to
them yet (the lead empties the list).  Everything else is strict, and
:func:`test_checker_finds_an_undocumented_parameter` shows the checker fails on a module that
breaks the rule.

The examples (``>>>``) in the public modules' docstrings run as doctests here
(:func:`test_examples_run`), one test per module, so ``make test`` (``pytest -n auto``) runs
them on all workers.
"""

from __future__ import annotations

import doctest
import importlib
import importlib.util
import inspect
import pkgutil
import re
import sys
import types

import pytest

#: packages whose non-underscore modules are all public
PUBLIC_PACKAGES = ("derive", "derive.models", "numeric", "numeric.models")
#: modules of other packages that are public (their functions are re-exported by the package)
PUBLIC_EXTRA = ("reports.pipeline", "reports.plant_report")

#: Modules being rewritten by other helpers (2026-12-21, issue 16): the parameter rule is not
#: applied to them yet.  The lead empties this list; nothing is added to it.
PENDING: tuple[str, ...] = ()


def public_modules() -> list[str]:
    """Every public module's dotted name (the packages' non-underscore modules, then the
    extras)."""
    names = []
    for package in PUBLIC_PACKAGES:
        try:
            pkg = importlib.import_module(package)
        except ModuleNotFoundError:
            continue
        for info in pkgutil.iter_modules(pkg.__path__):
            if not info.name.startswith("_") and not info.ispkg:
                names.append(f"{package}.{info.name}")
    return sorted(names) + list(PUBLIC_EXTRA)


def is_pending(module: str) -> bool:
    """Whether ``module`` is in :data:`PENDING` (``pkg.*`` names a whole package)."""
    return any(module == p or (p.endswith(".*") and module.startswith(p[:-1]))
               for p in PENDING)


def _function(obj):
    """The plain function behind ``obj`` (a ``functools`` wrapper, a static or class method),
    or ``None`` when ``obj`` is not one."""
    if isinstance(obj, (staticmethod, classmethod)):
        obj = obj.__func__
    inner = inspect.unwrap(obj) if callable(obj) else obj
    return inner if inspect.isfunction(inner) else None


def public_objects(module: types.ModuleType):
    """``(qualified name, object, function or None)`` of each public function, class and
    method of ``module`` (see the module docstring)."""
    for name in getattr(module, "__all__", ()):
        obj = getattr(module, name)
        if inspect.isclass(obj) and obj.__module__ == module.__name__:
            yield name, obj, None
            for attr, member in vars(obj).items():
                func = _function(member)
                if attr.startswith("_") or func is None:
                    continue
                if func.__qualname__.split(".")[0] != obj.__name__:
                    continue        # generated (dataclass) or borrowed from elsewhere
                yield f"{name}.{attr}", member, func
        else:
            func = _function(obj)
            if func is not None and func.__module__ == module.__name__:
                yield name, obj, func


def parameters_section(doc: str) -> str | None:
    """The body of the numpydoc ``Parameters`` section of ``doc`` (dedented), or ``None``."""
    match = re.search(r"^Parameters\n-{3,}\n(.*?)(?=^\S[^\n]*\n-{3,}\n|\Z)", doc,
                      re.M | re.S)
    return match.group(1) if match else None


def documented_names(section: str) -> set[str]:
    """The names of the ``name : type`` (or ``a, b : type``, ``*args``, ``**kwargs``) lines of a
    ``Parameters`` section; a bare ``name`` line (numpydoc allows the type to be left out)
    counts too."""
    names = set()
    for line in section.splitlines():
        if not line or line[0].isspace():
            continue
        head = line.split(" : ", 1)[0] if " : " in line else line.rstrip()
        for part in head.split(","):
            part = part.strip()
            if re.fullmatch(r"\*{0,2}[A-Za-z_]\w*", part):
                names.add(part)
    return names


def problems(module: types.ModuleType) -> list[str]:
    """Every breach of the rule in ``module``, one line each."""
    found = []
    if not (module.__doc__ or "").strip():
        found.append(f"{module.__name__}: no module docstring")
    for qualname, obj, func in public_objects(module):
        where = f"{module.__name__}.{qualname}"
        doc = inspect.getdoc(func if func is not None else obj) or ""
        if not doc.strip():
            found.append(f"{where}: no docstring")
            continue
        if func is None:
            continue
        signature = inspect.signature(func)
        wanted = []
        for name, par in signature.parameters.items():
            if name in ("self", "cls"):
                continue
            if par.kind is inspect.Parameter.VAR_POSITIONAL:
                wanted.append([f"*{name}"])
            elif par.kind is inspect.Parameter.VAR_KEYWORD:
                source = inspect.getsource(func)
                keys = sorted(set(re.findall(
                    rf"\b{name}(?:\[|\.get\(|\.pop\()\s*['\"](\w+)['\"]", source)))
                wanted.append([f"**{name}", *keys])
            else:
                wanted.append([name])
        section = parameters_section(doc)
        if section is None:
            if wanted:
                found.append(f"{where}: no Parameters section (parameters "
                             f"{', '.join(w[0] for w in wanted)})")
            continue
        names = documented_names(section)
        for options in wanted:
            if options[0].startswith("**") and len(options) > 1:
                if options[0] not in names and not set(options[1:]) <= names:
                    found.append(f"{where}: {options[0]} (or its keys {options[1:]}) "
                                 "not documented")
            elif options[0] not in names:
                found.append(f"{where}: parameter {options[0]!r} not documented")
        allowed = {o for options in wanted for o in options}
        for name in sorted(names - allowed):
            found.append(f"{where}: documents {name!r}, which is not a parameter")
    return found


MODULES = public_modules()
STRICT = [m for m in MODULES if not is_pending(m)]


def test_public_modules_found():
    """The discovery finds the modules the rule is about (it cannot pass on an empty list)."""
    for name in ("derive.parse", "derive.routh", "numeric.sbl", "numeric.lqr",
                 "derive.models.cips"):
        assert name in STRICT
    for name in PENDING:
        if not name.endswith(".*"):
            assert importlib.util.find_spec(name) is not None, f"{name} no longer exists"


@pytest.mark.parametrize("name", STRICT)
def test_public_api_documented(name):
    """Every public function, class and method of ``name`` has a docstring and every
    parameter documented in its ``Parameters`` section (module docstring)."""
    found = problems(importlib.import_module(name))
    assert not found, "\n".join(found)


@pytest.mark.parametrize("name", [m for m in MODULES if is_pending(m)])
def test_pending_modules_have_docstrings(name):
    """The pending modules still have a module docstring (the part of the rule every module of
    the project already keeps)."""
    assert (importlib.import_module(name).__doc__ or "").strip()


SYNTHETIC = '''
"""A module that breaks the rule."""

__all__ = ["good", "missing", "prose_only", "stale", "no_doc", "Thing", "star", "kw"]


def good(x, y=1, *, z=None):
    """Add.

    Parameters
    ----------
    x, y : float
        The terms.
    z : None
        Unused.
    """


def missing(x, y):
    """Parameters
    ----------
    x : float
        Documented; y is not.
    """


def prose_only(x):
    """Uses ``x`` but has no Parameters section."""


def stale(x):
    """Stale entry.

    Parameters
    ----------
    x : float
        Fine.
    old : int
        No longer a parameter.
    """


def no_doc(x):
    pass


class Thing:
    """A class."""

    def method(self, a):
        """No section for ``a``."""


def star(*items, **options):
    """Parameters
    ----------
    *items : float
        The items.
    """


def kw(**options):
    """Reads a key.

    Parameters
    ----------
    other : int
        Not a key it reads.
    """
    return options.get("size")


def _private(x):
    """Not public: not checked."""
'''


def _synthetic_module(tmp_path, monkeypatch):
    path = tmp_path / "pidkit_synthetic_docs.py"
    path.write_text(SYNTHETIC)
    monkeypatch.syspath_prepend(str(tmp_path))
    sys.modules.pop("pidkit_synthetic_docs", None)
    return importlib.import_module("pidkit_synthetic_docs")


def test_checker_finds_an_undocumented_parameter(tmp_path, monkeypatch):
    """The checker reports each kind of breach, and only those, on a hand-written module."""
    found = problems(_synthetic_module(tmp_path, monkeypatch))
    joined = "\n".join(found)
    assert "good" not in joined
    assert "_private" not in joined
    expected = [
        "pidkit_synthetic_docs.missing: parameter 'y' not documented",
        "pidkit_synthetic_docs.prose_only: no Parameters section (parameters x)",
        "pidkit_synthetic_docs.stale: documents 'old', which is not a parameter",
        "pidkit_synthetic_docs.no_doc: no docstring",
        "pidkit_synthetic_docs.Thing.method: no Parameters section (parameters a)",
        "pidkit_synthetic_docs.star: parameter '**options' not documented",
        "pidkit_synthetic_docs.kw: **options (or its keys ['size']) not documented",
        "pidkit_synthetic_docs.kw: documents 'other', which is not a parameter",
    ]
    assert sorted(found) == sorted(expected)


def test_checker_finds_a_missing_module_docstring(tmp_path, monkeypatch):
    """A module without a docstring is reported."""
    module = _synthetic_module(tmp_path, monkeypatch)
    module.__doc__ = None
    assert "pidkit_synthetic_docs: no module docstring" in problems(module)


# ---------------------------------------------------------------------------------------------
# the examples


#: ``ELLIPSIS`` (``...`` in an expected output), ``NORMALIZE_WHITESPACE``: the doctest options
#: every example runs with; a number is printed rounded by the example itself.
DOCTEST_FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def examples(name: str) -> list[doctest.DocTest]:
    """The doctests of module ``name`` (its docstrings' ``>>>`` examples), non-empty ones."""
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    return [t for t in finder.find(module, name) if t.examples]


EXAMPLE_MODULES = [m for m in MODULES if examples(m)]


@pytest.mark.parametrize("name", EXAMPLE_MODULES)
def test_examples_run(name):
    """The ``>>>`` examples of ``name`` give the output they show."""
    runner = doctest.DocTestRunner(optionflags=DOCTEST_FLAGS)
    out = []
    for test in examples(name):
        runner.run(test, out=out.append)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, "".join(out)


@pytest.mark.parametrize("name", STRICT)
def test_strict_modules_have_an_example(name):
    """Every public module outside :data:`PENDING` with a public function has at least one
    runnable example."""
    module = importlib.import_module(name)
    if not any(func is not None for _, _, func in public_objects(module)):
        pytest.skip("no public function")
    assert name in EXAMPLE_MODULES, f"{name} has no >>> example"


def test_example_runner_can_fail():
    """A wrong expected output fails the runner (so :func:`test_examples_run` can fail)."""
    test = doctest.DocTestParser().get_doctest(">>> print(1 + 1)\n3\n", {}, "t", None, 0)
    runner = doctest.DocTestRunner(optionflags=DOCTEST_FLAGS)
    runner.run(test, out=lambda s: None)
    assert runner.summarize(verbose=False).failed == 1
