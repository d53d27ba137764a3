"""The ``pidkit`` command line: an argparse dispatcher over the modules of :mod:`reports.commands`.

Contract (``../shared/DESIGN.md``, "Command line"): every command takes ``--json`` (one JSON
object on stdout) and fails with ONE line on stderr:

- usage errors and :class:`derive.errors.InputError` -> ``pidkit: error: <message>``, exit 2;
- numerical failure on legal but extreme inputs -> ``pidkit: error: numerical failure ...``,
  exit 2: every command runs under :func:`numeric_guard` (numpy overflow and invalid operations
  raise instead of warning; a ``RuntimeWarning`` of numpy/scipy becomes an error; a singular-matrix
  ``LinAlgError`` or an ``OverflowError`` becomes :class:`derive.errors.NumericalError`), and
  results are written by :mod:`reports.strict_json` (no ``NaN``/``Infinity`` ever reaches stdout:
  infinities are the strings ``"inf"``/``"-inf"``, a NaN is a numerical failure).  A command module
  that handles floating point itself (``pidkit build``: studies record divergence as data) sets
  ``NUMERIC_GUARD = False``;
- any other exception -> ``pidkit: internal error: <Type>: <message>``, exit 1 (the traceback is
  printed only when the environment variable ``PIDKIT_DEBUG=1``).

Commands are discovered, not listed: every module of :mod:`reports.commands` is imported and its
``add_parser(subparsers)`` called.  A command module that fails to import does not take the other
commands down: its name is still registered and running it reports the import error (exit 1).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import pkgutil
import sys
import traceback
import warnings
from collections.abc import Sequence
from types import ModuleType

PROG = "pidkit"


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


class PidkitParser(argparse.ArgumentParser):
    """ArgumentParser whose errors are a single ``pidkit: error: ...`` line and exit status 2
    (argparse's default prints the usage first; sub-parsers use this class too)."""

    def error(self, message: str):
        sys.stderr.write(f"{PROG}: error: {_one_line(message)}\n")
        sys.exit(2)


def _add_json_flag(parser: argparse.ArgumentParser) -> None:
    if "--json" not in parser._option_string_actions:
        parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def _broken_command(subparsers, name: str, exc: BaseException) -> None:
    """Register ``name`` so that running it reports why its module could not be imported."""
    parser = subparsers.add_parser(name, help=f"(unavailable: {type(exc).__name__})")

    def run(args):
        raise exc

    parser.set_defaults(func=run, _broken=True)


def command_modules() -> list[tuple[str, ModuleType | BaseException]]:
    """``(name, module or import exception)`` for every module of :mod:`reports.commands`."""
    import reports.commands as package

    found = []
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        try:
            found.append((info.name, importlib.import_module(f"{package.__name__}.{info.name}")))
        except Exception as exc:  # a broken command must not break the others
            found.append((info.name, exc))
    return found


def build_parser() -> PidkitParser:
    parser = PidkitParser(
        prog=PROG,
        description="pidkit: verified PID derivations and the reproducible thesis report.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=PidkitParser)
    for name, module in command_modules():
        before = set(subparsers.choices)
        if isinstance(module, BaseException):
            _broken_command(subparsers, name, module)
            continue
        try:
            module.add_parser(subparsers)
        except Exception as exc:
            if name not in subparsers.choices:
                _broken_command(subparsers, name, exc)
            continue
        for new in set(subparsers.choices) - before:
            _add_json_flag(subparsers.choices[new])
    return parser


def _module(args: argparse.Namespace) -> ModuleType | None:
    return sys.modules.get(getattr(args.func, "__module__", ""), None)


@contextlib.contextmanager
def numeric_guard(active: bool = True):
    """Run a command so that floating-point trouble is an error, not a warning or a NaN.

    numpy overflow and invalid operations raise :class:`FloatingPointError` (division by zero and
    underflow keep their IEEE results: inf and 0 are meaningful there); any ``RuntimeWarning``
    (numpy's, scipy's ``LinAlgWarning``, an ODE solver's) is raised as an error; all of these,
    and ``OverflowError`` / ``numpy.linalg.LinAlgError``, leave as
    :class:`derive.errors.NumericalError` with one line saying what failed."""
    if not active:
        yield
        return
    import numpy as np

    from derive.errors import NumericalError

    try:
        with np.errstate(over="raise", invalid="raise", divide="ignore", under="ignore"), \
                warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            yield
    except (FloatingPointError, OverflowError, RuntimeWarning, np.linalg.LinAlgError) as exc:
        what = _one_line(exc) or type(exc).__name__
        raise NumericalError(
            f"numerical failure ({what}): the inputs are legal but the computation leaves what "
            "double precision can represent; try values of a more moderate size") from exc


def _emit(args: argparse.Namespace, result: object) -> None:
    from reports.strict_json import dumps

    module = _module(args)
    if getattr(args, "json", False):
        text = dumps(result)
    else:
        fmt = getattr(module, "format_text", None)
        text = fmt(result) if fmt is not None else dumps(result, indent=2)
    sys.stdout.write(text.rstrip("\n") + "\n")
    sys.stdout.flush()


def _exit_status(args: argparse.Namespace, result: object) -> int:
    module = _module(args)
    hook = getattr(module, "exit_status", None)
    return int(hook(result)) if hook is not None else 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``pidkit`` with ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    from derive.errors import InputError

    debug = os.environ.get("PIDKIT_DEBUG") == "1"
    try:
        parser = build_parser()
    except Exception as exc:
        return _internal_error(exc, debug)
    try:
        args, extra = parser.parse_known_args(list(argv) if argv is not None else None)
        if extra and not getattr(args, "_broken", False):
            parser.error(f"unrecognized arguments: {' '.join(extra)}")
        if getattr(args, "func", None) is None:
            names = ", ".join(sorted(parser._subparsers._group_actions[0].choices))
            parser.error(f"a command is required (one of: {names})")
    except SystemExit as exc:  # usage errors (2), --help (0)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    try:
        with numeric_guard(getattr(_module(args), "NUMERIC_GUARD", True)):
            result = args.func(args)
            _emit(args, result)
        return _exit_status(args, result)
    except InputError as exc:
        if debug:
            traceback.print_exc()
        sys.stderr.write(f"{PROG}: error: {_one_line(exc)}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write(f"{PROG}: error: interrupted\n")
        return 130
    except Exception as exc:
        return _internal_error(exc, debug)


def _internal_error(exc: Exception, debug: bool) -> int:
    if debug:
        traceback.print_exception(exc)
    sys.stderr.write(f"{PROG}: internal error: {type(exc).__name__}: {_one_line(exc)}\n")
    return 1


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
