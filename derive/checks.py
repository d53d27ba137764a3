"""The cross-check registry: each derivation names the numeric check that verifies it.

The design card's rule "a numeric simulator checks each derivation" (issue 16 item 6), made
explicit next to the code.  Every public function of a derivation module (:data:`MODULES`)
carries one declaration:

- :func:`verified_by` -- the pytest node ids of the tests that compare the derivation with an
  independent numeric computation (simulation, polynomial roots, python-control, SciPy, a
  numeric evaluation at random points), and/or a study computation (:func:`study`), plus the
  thesis equation numbers it implements::

      @verified_by("tests/test_routh.py::test_root_counts_match_construction",
                   equations=("3.19",))
      def root_counts(...): ...

- :func:`not_derivation` -- a helper or accessor (symbol tables, printers, transcriptions of
  the printed text, comparison tools), with the reason;
- :func:`unchecked` -- a derivation with no numeric check yet, with the reason (the meta-test
  ``tests/test_check_registry.py`` fails on these unless they are on its allow-list).

The decorators return the function itself (no wrapper): behaviour, signature, docstring and call
speed are unchanged; declaring costs one dictionary entry at import.  This module imports the
standard library only (no SymPy), so importing it costs nothing.  :func:`registry` lists the
declarations (for the report's "Derivations and their checks" page); it imports the derivation
modules, so SymPy.  A build also runs *quick checks* of some derivations itself
(``reports/quick_checks.py``, keyed by ``module.function``: they need numpy and python-control,
which ``derive/`` may not import) and the page shows their last result.
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["MODULES", "INFRASTRUCTURE", "Study", "study", "verified_by", "not_derivation",
           "unchecked", "declaration", "public_functions", "missing", "registry",
           "EQUATION_PATTERN", "TEST_ID_PATTERN", "STUDY_ID_PATTERN"]

#: The derivation modules: each public function derives something from the thesis (equations,
#: models, matchings, bounds) or is declared a helper.
MODULES = (
    "derive.adaptive",
    "derive.adaptive_stability",
    "derive.cips_mass",
    "derive.imc",
    "derive.kharitonov",
    "derive.cips_kharitonov",
    "derive.lfc_qrawcp",
    "derive.lqg",
    "derive.polynomials",
    "derive.qrawcp",
    "derive.routh",
    "derive.rules_algebra",
    "derive.sbl",
    "derive.simo",
    "derive.worst_case",
    "derive.models.cips",
    "derive.models.lfc",
    "derive.models.rips",
)

#: Modules of ``derive/`` that derive nothing from the thesis (tools the derivations use), with
#: the reason they are left out of the registry.
INFRASTRUCTURE = {
    "derive._lazy": "lazy package namespaces",
    "derive.checks": "this registry",
    "derive.codegen": "code generation from SymPy formulas",
    "derive.errors": "the error types",
    "derive.inputs": "the loader of the thesis input tables (data, derive/data/inputs.toml)",
    "derive.parse": "the restricted parser of user input",
    "derive.plaintext": "a printer of formulas as plain text",
    "derive.plantfile": "the expressions of a user's plant file (parsing and checks)",
}

#: A thesis equation number: chapter digit or appendix letter, a dot, a number ("3.19",
#: "5.112", "B.1").
EQUATION_PATTERN = re.compile(r"^(?:[1-9]|[A-Z])\.[1-9][0-9]*$")
#: A pytest node id of a test function (optionally in a class): ``tests/test_x.py::test_y``.
TEST_ID_PATTERN = re.compile(r"^tests/test_\w+\.py::(?:\w+::)?test_\w+$")
#: A study id as the report registers it: ``<chapter>/<name>`` ("ch5/robust").
STUDY_ID_PATTERN = re.compile(r"^ch[0-9]/[\w-]+$")

_DECLARATIONS: dict[tuple[str, str], dict] = {}


@dataclass(frozen=True)
class Study:
    """A study computation that checks a derivation: the study ``id`` (``"ch5/robust"``) and
    what it compares (one line)."""

    id: str
    compares: str


def study(study_id: str, compares: str) -> Study:
    """A study check for :func:`verified_by`: ``study("ch5/robust", "the Kharitonov verdicts
    against the roots on a grid of the box")``.

    Parameters
    ----------
    study_id : str
        The study id as the report registers it, ``<chapter>/<name>``
        (:data:`STUDY_ID_PATTERN`).
    compares : str
        What the study compares, one line (not blank; stripped).

    Returns
    -------
    Study

    Raises
    ------
    ValueError
        On a malformed id or a blank ``compares``.

    Examples
    --------
    >>> study("ch5/robust", "  the verdicts against the roots  ")
    Study(id='ch5/robust', compares='the verdicts against the roots')
    >>> study("robust", "x")
    Traceback (most recent call last):
    ...
    ValueError: study id 'robust' is not <chapter>/<name>
    """
    if not STUDY_ID_PATTERN.match(study_id):
        raise ValueError(f"study id {study_id!r} is not <chapter>/<name>")
    if not compares.strip():
        raise ValueError("a study check says what it compares")
    return Study(study_id, compares.strip())


def _name(func: Callable) -> tuple[str, str]:
    inner = getattr(func, "__wrapped__", func)
    return func.__module__, getattr(func, "__name__", None) or inner.__name__


def _declare(func: Callable, entry: dict) -> Callable:
    key = _name(func)
    if key in _DECLARATIONS:
        raise ValueError(f"{key[0]}.{key[1]} is declared twice")
    _DECLARATIONS[key] = entry
    return func


def verified_by(*checks: str | Study, equations: tuple[str, ...] = ()) -> Callable:
    """Declare the numeric checks of a derivation: test node ids (``"tests/test_x.py::test_y"``;
    a parametrised test by its base name) and/or :func:`study` checks; ``equations`` the thesis
    equation numbers it implements.  Returns the function unchanged.

    Parameters
    ----------
    *checks : str or Study
        At least one: pytest node ids (:data:`TEST_ID_PATTERN`) and/or :func:`study` checks.
    equations : tuple of str, optional
        The thesis equation numbers the derivation implements (:data:`EQUATION_PATTERN`).

    Returns
    -------
    callable
        The decorator; it records the declaration and returns the function itself.

    Raises
    ------
    ValueError
        With no check, on a check that is neither kind, or a malformed equation number.

    Examples
    --------
    >>> from derive import routh
    >>> entry = declaration(routh.test_function)      # declared with verified_by
    >>> entry["equations"], entry["checks"]
    (['5.26'], [{'kind': 'test', 'id': 'tests/test_routh.py::test_k_family_third_order'}])
    >>> verified_by("a prose note")
    Traceback (most recent call last):
    ...
    ValueError: 'a prose note' is neither a test node id nor a study check
    """
    if not checks:
        raise ValueError("verified_by needs at least one check")
    items = []
    for c in checks:
        if isinstance(c, Study):
            items.append({"kind": "study", "id": c.id, "compares": c.compares})
        elif isinstance(c, str) and TEST_ID_PATTERN.match(c):
            items.append({"kind": "test", "id": c})
        else:
            raise ValueError(f"{c!r} is neither a test node id nor a study check")
    for eq in equations:
        if not (isinstance(eq, str) and EQUATION_PATTERN.match(eq)):
            raise ValueError(f"{eq!r} is not a thesis equation number")
    entry = {"status": "checked", "equations": list(equations), "checks": items, "reason": ""}
    return lambda func: _declare(func, entry)


def not_derivation(reason: str) -> Callable:
    """Declare a public function a helper or accessor, not a derivation (``reason`` says why).
    Returns the function unchanged.

    Parameters
    ----------
    reason : str
        Why the function is not a derivation (not blank).

    Returns
    -------
    callable
        The decorator; it records the declaration and returns the function itself.

    Examples
    --------
    >>> from derive import cips_mass
    >>> declaration(cips_mass.exact)["status"]        # declared with not_derivation
    'not a derivation'
    >>> not_derivation(" ")
    Traceback (most recent call last):
    ...
    ValueError: not_derivation needs a reason
    """
    if not reason.strip():
        raise ValueError("not_derivation needs a reason")
    entry = {"status": "not a derivation", "equations": [], "checks": [], "reason": reason}
    return lambda func: _declare(func, entry)


def unchecked(reason: str, *, equations: tuple[str, ...] = ()) -> Callable:
    """Declare a derivation that has no numeric check yet (``reason`` says why).  Returns the
    function unchanged.

    Parameters
    ----------
    reason : str
        Why there is no numeric check yet (not blank).
    equations : tuple of str, optional
        The thesis equation numbers the derivation implements (not validated here).

    Returns
    -------
    callable
        The decorator; it records the declaration and returns the function itself.

    Examples
    --------
    >>> unchecked("")
    Traceback (most recent call last):
    ...
    ValueError: unchecked needs a reason
    """
    if not reason.strip():
        raise ValueError("unchecked needs a reason")
    entry = {"status": "unchecked", "equations": list(equations), "checks": [], "reason": reason}
    return lambda func: _declare(func, entry)


def declaration(func: Callable) -> dict | None:
    """The declaration of ``func`` (a copy), or ``None``.

    Parameters
    ----------
    func : callable
        A function (or ``functools`` wrapper), looked up by module and name.

    Returns
    -------
    dict or None
        ``{"status", "equations", "checks", "reason"}``; a copy, so editing it changes nothing.

    Examples
    --------
    >>> from derive import routh
    >>> declaration(routh.root_counts)["status"]
    'checked'
    >>> declaration(len) is None
    True
    """
    entry = _DECLARATIONS.get(_name(func))
    if entry is None:
        return None
    return {**entry, "equations": list(entry["equations"]),
            "checks": [dict(c) for c in entry["checks"]]}


def public_functions(module) -> list[str]:
    """The public functions of ``module``: the names of its ``__all__`` (else its names without
    a leading underscore) that are functions defined in it (classes and constants left out).

    Parameters
    ----------
    module : module
        The module to list.

    Returns
    -------
    list of str
        The names, sorted.

    Examples
    --------
    >>> import derive.checks
    >>> public_functions(derive.checks)[:3]
    ['declaration', 'missing', 'not_derivation']
    """
    names = getattr(module, "__all__", None)
    if names is None:
        names = [n for n in vars(module) if not n.startswith("_")]
    out = []
    for n in names:
        obj = getattr(module, n, None)
        inner = getattr(obj, "__wrapped__", obj)
        if (callable(obj) and not isinstance(obj, type) and hasattr(inner, "__code__")
                and getattr(obj, "__module__", None) == module.__name__):
            out.append(n)
    return sorted(out)


def missing(module) -> list[str]:
    """The public functions of ``module`` that carry no declaration.

    Parameters
    ----------
    module : module
        The module to check (a derivation module of :data:`MODULES`).

    Returns
    -------
    list of str
        The undeclared public functions' names, sorted.

    Examples
    --------
    >>> import derive.routh
    >>> missing(derive.routh)
    []
    """
    return [n for n in public_functions(module) if declaration(getattr(module, n)) is None]


def registry() -> list[dict]:
    """Every public function of every derivation module with its declaration, sorted by module
    and function: ``{"module", "function", "status"`` (``checked``, ``not a derivation``,
    ``unchecked``, ``missing``), ``"equations"``, ``"checks"`` (``{"kind": "test"|"study",
    "id", ...}``), ``"reason"}``.  JSON-serialisable and deterministic."""
    rows = []
    for name in MODULES:
        module = importlib.import_module(name)
        for fn in public_functions(module):
            entry = declaration(getattr(module, fn)) or {
                "status": "missing", "equations": [], "checks": [], "reason": ""}
            rows.append({"module": name, "function": fn, **entry})
    return sorted(rows, key=lambda r: (r["module"], r["function"]))
