"""One source of dependencies: pyproject.toml; requirements.lock is compiled from it.

``make lock`` runs pip-compile on pyproject.toml (the ``[project]`` dependencies and the
``test`` extra, plus the build dependency setuptools); ``make report`` installs the lock.  These
tests fail when a dependency is added to pyproject.toml without recompiling the lock, when a pin
no longer satisfies pyproject's range, or when a second list of dependencies comes back.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]


def pins(text: str) -> dict[str, str]:
    out = {}
    for line in text.splitlines():
        m = re.fullmatch(r"([A-Za-z0-9_.\-]+)==([^\s;#]+)(\s*;.*)?", line.strip())
        if m:
            out[canonicalize_name(m.group(1))] = m.group(2)
    return out


def declared() -> list[Requirement]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    reqs = list(project["project"]["dependencies"])
    reqs += project["project"]["optional-dependencies"]["test"]
    reqs += project["build-system"]["requires"]
    return [Requirement(r) for r in reqs]


def test_the_lock_is_compiled_from_pyproject():
    text = (ROOT / "requirements.lock").read_text(encoding="utf-8")
    assert "pip-compile" in text and "pyproject.toml" in text.split("\n\n", 1)[0]
    assert not (ROOT / "requirements.in").exists(), "a second list of dependencies"
    assert "--index-url" not in text and "--find-links" not in text  # no machine's mirrors


def test_every_declared_dependency_is_pinned_within_its_range():
    locked = pins((ROOT / "requirements.lock").read_text(encoding="utf-8"))
    for req in declared():
        name = canonicalize_name(req.name)
        assert name in locked, f"{req.name} is in pyproject.toml but not in requirements.lock"
        assert req.specifier.contains(locked[name], prereleases=True), (
            f"{req.name}=={locked[name]} does not satisfy pyproject.toml's {req}")


def test_the_pin_parser_reads_a_lock_line():
    assert pins("numpy==2.4.6\n    # via scipy\nfoo-bar==1.0 ; python_version<'4'\n") == {
        "numpy": "2.4.6", "foo-bar": "1.0"}


#: the import names pidkit installs (the design card's folders; docs/architecture.md, "Import
#: names")
TOP_LEVEL = ("derive", "numeric", "reports", "gui")


def test_no_other_distribution_installs_our_import_names():
    """The top-level names stay the design card's folders; a second distribution that installs
    one of them into the same environment would shadow or be shadowed by pidkit's: detect it."""
    from importlib.metadata import packages_distributions

    owners = packages_distributions()
    clashes = {n: owners[n] for n in TOP_LEVEL if set(owners.get(n, ["pidkit"])) != {"pidkit"}}
    assert not clashes, f"other distributions install pidkit's import names: {clashes}"
    import derive
    import numeric
    import reports

    for module in (derive, numeric, reports):
        assert Path(module.__file__).resolve().parent.parent == ROOT, module.__file__
