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

Commands are discovered (the modules of :mod:`reports.commands`), and only the command that runs
is imported: :data:`COMMANDS` holds the name and one-line help of every known command module, so
``pidkit --help`` and the sub-parsers of the other commands are built without importing them
(a command module imports SymPy, SciPy or python-control at its top, and each of those costs
more than the whole dispatch); the named command's module is imported and its
``add_parser(subparsers)`` called.  A module missing from the table is imported as before (it
works, only slower; ``tests/test_startup.py`` checks that the table matches the modules).  A
command module that fails to import does not take the other commands down: its name is still
registered and running it reports the import error (exit 1).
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
from dataclasses import dataclass
from types import ModuleType

PROG = "pidkit"

#: ``{module name: (command name, help)}`` of the command modules: what ``pidkit --help`` lists
#: and what the sub-parsers of the commands that do not run are built from (the help text is the
#: one the module's ``add_parser`` gives; tests/test_startup.py checks both against the modules).
COMMANDS: dict[str, tuple[str, str]] = {
    "adaptive_law": ("adaptive-law", "the adaptive weight-update law (4.13)-(4.14) of NUM/DEN "
                     "and its ratio-of-rates form"),
    "build": ("build", "regenerate the report (build/report/)"),
    "cips": ("cips", "cart inverted pendulum (Chapter 5): mass-bound"),
    "gui": ("gui", "interactive animated GUI of the cart/rotary pendulums (Section 5.6)"),
    "infer_weights": ("infer-weights",
                      "inverse QRAWCP: a diagonal Q reproducing a given PID gain set"),
    "kharitonov": ("kharitonov", "Kharitonov polynomials and the robust-stability verdict of "
                   "an interval polynomial"),
    "ledger": ("ledger", "the ledger of the last build"),
    "lfc": ("lfc", "load frequency control (Chapter 6): worst-case, design"),
    "lqg": ("lqg", "LQG compensator (LQR + Kalman filter) for an all-pole plant NUM/DEN"),
    "plant": ("plant", "your own plant: plant new NAME | plant analyse FILE | plant report "
              "FILE --out DIR"),
    "qrawcp": ("qrawcp", "QRAWCP PID (LQR + compensating pole) for a proper plant NUM/DEN"),
    "rips": ("rips", "rotary inverted pendulum (Section 3.6.3, Appendix B): model"),
    "routh": ("routh", "Routh array, Krishnamurthi critical values and the stable intervals of "
              "a one-parameter polynomial"),
    "sbl": ("sbl", "stability boundary locus and stable (Kp, Ki) regions of NUM/DEN for a "
            "fixed Kd"),
    "sweep": ("sweep", "sweep a plant file's parameter box: stability, Routh margin, step specs "
              "and indices (Monte Carlo or grid; locally or on dask)"),
}


@dataclass(frozen=True)
class Command:
    """A command module that is not imported yet: its module path, command name and help."""

    module: str
    name: str
    help: str

    def load(self) -> ModuleType:
        return importlib.import_module(self.module)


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


def command_modules() -> list[tuple[str, ModuleType | Command | BaseException]]:
    """``(name, entry)`` for every module of :mod:`reports.commands`: a :class:`Command` (not
    imported) for the modules of :data:`COMMANDS`, else the imported module, or the exception
    its import raised."""
    import reports.commands as package

    found: list[tuple[str, ModuleType | Command | BaseException]] = []
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = f"{package.__name__}.{info.name}"
        if info.name in COMMANDS:
            found.append((info.name, Command(module, *COMMANDS[info.name])))
            continue
        try:
            found.append((info.name, importlib.import_module(module)))
        except Exception as exc:  # a broken command must not break the others
            found.append((info.name, exc))
    return found


def command_named(argv: Sequence[str] | None) -> str | None:
    """The command ``argv`` runs: its first word that is not an option (the top-level parser
    has no option that takes a value), or ``None``."""
    return next((a for a in argv or () if not a.startswith("-")), None)


def _placeholder(subparsers, command: Command) -> None:
    """A sub-parser with the command's name and help only (for the listing of ``--help``)."""
    subparsers.add_parser(command.name, help=command.help)


def build_parser(argv: Sequence[str] | None = None) -> PidkitParser:
    """The ``pidkit`` parser for ``argv``: the sub-parser of the command ``argv`` names is the
    module's own (the module imported), the others are :func:`_placeholder` s."""
    parser = PidkitParser(
        prog=PROG,
        description="pidkit: verified PID derivations and the reproducible thesis report.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=PidkitParser)
    wanted = command_named(argv)
    for name, module in command_modules():
        before = set(subparsers.choices)
        if isinstance(module, Command):
            if module.name != wanted:
                _placeholder(subparsers, module)
                _add_json_flag(subparsers.choices[module.name])
                continue
            try:
                module = module.load()
            except Exception as exc:  # a broken command must not break the others
                _broken_command(subparsers, COMMANDS[name][0], exc)
                continue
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
    argv = list(argv) if argv is not None else sys.argv[1:]
    try:
        parser = build_parser(argv)
    except Exception as exc:
        return _internal_error(exc, debug)
    try:
        args, extra = parser.parse_known_args(argv)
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
