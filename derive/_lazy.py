"""Lazy package namespaces (PEP 562) for :mod:`derive` and :mod:`numeric`: every submodule is an
attribute imported on first use, and a few short names are re-exported from their modules, so
``import numeric`` costs nothing until a name is used."""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable, Mapping


def lazy_namespace(package: str, path, exports: Mapping[str, str]
                   ) -> tuple[list[str], Callable, Callable]:
    """``(__all__, __getattr__, __dir__)`` for the package ``package`` whose folder list is
    ``path``; ``exports`` maps a re-exported name to the module that defines it."""
    submodules = tuple(sorted(m.name for m in pkgutil.iter_modules(path)
                              if not m.name.startswith("_")))
    names = sorted(set(submodules) | set(exports))
    namespace = importlib.import_module(package).__dict__

    def __getattr__(name: str):
        if name in exports:
            value = getattr(importlib.import_module(exports[name]), name)
        elif name in submodules:
            value = importlib.import_module(f"{package}.{name}")
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        namespace[name] = value
        return value

    def __dir__():
        return sorted(set(namespace) | set(names))

    return names, __getattr__, __dir__


class LazyModule:
    """Stands for the module ``name`` in the global ``namespace`` of a module until an attribute
    is first read: then it imports the module, puts it in ``namespace[alias]`` (so later reads
    cost nothing) and returns the attribute.  ``sympy = LazyModule("sympy", globals())`` lets a
    module whose cheap paths do not need SymPy (a number literal, a coefficient list, generated
    code loaded from disk) be imported without it."""

    def __init__(self, name: str, namespace: dict, alias: str | None = None):
        self._name = name
        self._namespace = namespace
        self._alias = alias or name.rpartition(".")[2]

    def __getattr__(self, attr: str):
        module = importlib.import_module(self._name)
        self._namespace[self._alias] = module
        return getattr(module, attr)

    def __repr__(self) -> str:
        return f"<lazy module {self._name!r} (not imported yet)>"
