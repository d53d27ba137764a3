"""The plant file of ``pidkit plant`` (TOML): a transfer function in named parameters, each with a
nominal value and optionally an uncertainty interval, plus design and analysis options.

Format (``docs/plant-file.md``; the key names are fixed, tests outside the project use them)::

    name = "DC motor, position"
    [plant]
    num = "K"
    den = "s*((J*s + b)*(L*s + R) + K^2)"
    [parameters]                 # a number, or {nominal = x, interval = [lo, hi]}
    J = { nominal = 0.01, interval = [0.008, 0.015] }
    b = 0.1
    [design]                     # optional: q = [..] (diagonal of Q, default ones), r = 1.0,
                                 # lam_rule = "auto" (default) | kd | value:X | coefficient |
                                 # s3 | dominant:M, delta = 0 (with "coefficient")
    [controller]                 # optional: a fixed PID Kp, Ki (required), Kd (default 0)
                                 # used instead of the design
    [analysis]                   # optional: bounds = ["J"], samples = 4096, seed = 0,
                                 # horizon = <s> (step response; default from its modes)

:func:`load` reads and validates a file, :func:`from_mapping` a parsed table; both return a
:class:`PlantFile` or raise ONE :class:`derive.errors.InputError` line naming the file, the key
and the problem: not found / not TOML, unknown keys (a typo guard at every level), wrong types,
non-finite numbers, an empty interval (lo > hi), a nominal value outside its interval, an
unknown or undeclared parameter in an expression (the parser of :mod:`derive.plantfile`), an
improper plant or a denominator whose leading coefficient vanishes in the box, ``q`` of the
wrong length, ``r <= 0``, an unknown ``lam_rule``, ``bounds`` naming an unknown or unused
parameter, both ``[design]`` and ``[controller]``.  A declared parameter the plant does not use
is allowed, with a warning (:attr:`PlantFile.warnings`).

Numbers are taken exactly from their decimal text (``0.01`` is ``1/100``: Python's shortest
repr of the TOML float, parsed by :func:`derive.parse.parse_number`), so the symbolic analysis
works with the values as written.

:meth:`PlantFile.as_floats` gives the nominal plant ``(num, den)`` (floats, highest power first,
den monic) for :func:`numeric.qrawcp.design`, :func:`numeric.sbl.stable_region` and the
simulator; :meth:`PlantFile.coefficients` evaluates the plant and the PID loop coefficients at
many parameter points through code generated from the SymPy expressions
(:func:`derive.codegen.generate`, cached on disk by content hash).
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import stat
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import sympy

from derive import plantfile as dp
from derive.errors import InputError
from derive.parse import Plant, parse_number

__all__ = [
    "AnalysisOptions",
    "ControllerSpec",
    "DesignOptions",
    "MAX_FILE_BYTES",
    "Parameter",
    "PlantFile",
    "from_mapping",
    "load",
    "read_bytes",
]

MAX_FILE_BYTES = 1 << 20
"""Largest plant file read (a plant file is a few hundred bytes)."""
MAX_SAMPLES = 1 << 16
LAM_RULES = ("auto", "kd", "value", "coefficient", "s3", "dominant")

_TOP = ("name", "plant", "parameters", "design", "controller", "analysis")
_PLANT = ("num", "den")
_PARAM = ("nominal", "interval")
_DESIGN = ("q", "r", "lam_rule", "delta")
_CONTROLLER = ("Kp", "Ki", "Kd")
_ANALYSIS = ("bounds", "samples", "seed", "horizon")


# --------------------------------------------------------------------------------------------
# the object


@dataclass(frozen=True)
class Parameter:
    """A named parameter: exact ``nominal`` value, optional exact ``interval`` ``(lo, hi)``."""

    name: str
    nominal: sympy.Rational
    interval: tuple[sympy.Rational, sympy.Rational] | None = None

    @property
    def uncertain(self) -> bool:
        """True when the interval has a positive width (``lo == hi`` is a fixed value)."""
        return self.interval is not None and bool(self.interval[0] < self.interval[1])

    def to_json(self) -> dict:
        """``{"nominal", "interval", "uncertain"}`` as floats (JSON-ready)."""
        return {"nominal": float(self.nominal),
                "interval": None if self.interval is None else [float(v) for v in self.interval],
                "uncertain": self.uncertain}


@dataclass(frozen=True)
class DesignOptions:
    """``[design]``: the QRAWCP weights and rule (``q`` ``None``: ones)."""

    q: tuple[float, ...] | None = None
    r: float = 1.0
    lam_rule: str = "auto"
    delta: float = 0.0

    def to_json(self) -> dict:
        """``{"q", "r", "lam_rule", "delta"}`` (JSON-ready)."""
        return {"q": None if self.q is None else list(self.q), "r": self.r,
                "lam_rule": self.lam_rule, "delta": self.delta}


@dataclass(frozen=True)
class ControllerSpec:
    """``[controller]``: a fixed PID ``Kp + Ki/s + Kd s``."""

    Kp: float
    Ki: float
    Kd: float = 0.0

    def to_json(self) -> dict:
        """``{"Kp", "Ki", "Kd"}`` (JSON-ready)."""
        return {"Kp": self.Kp, "Ki": self.Ki, "Kd": self.Kd}


@dataclass(frozen=True)
class AnalysisOptions:
    """``[analysis]``: parameters for the Routh/Krishnamurthi intervals (``bounds``), the
    sampled box check (``samples`` Sobol points, ``seed``) and the step-response ``horizon``
    (seconds; ``None``: from the closed-loop poles)."""

    bounds: tuple[str, ...] = ()
    samples: int = 4096
    seed: int = 0
    horizon: float | None = None

    def to_json(self) -> dict:
        """``{"bounds", "samples", "seed", "horizon"}`` (JSON-ready)."""
        return {"bounds": list(self.bounds), "samples": self.samples, "seed": self.seed,
                "horizon": self.horizon}


@dataclass(frozen=True)
class PlantFile:
    """A validated plant file.  ``parameters`` in declaration order; ``design`` is ``None``
    when a fixed ``controller`` is given; ``source`` names the file in messages."""

    name: str
    source: str
    expressions: dp.PlantExpressions
    parameters: dict[str, Parameter]
    design: DesignOptions | None
    controller: ControllerSpec | None
    analysis: AnalysisOptions
    warnings: tuple[str, ...] = ()
    hidden_factor: str = "1"
    _plant: Plant = field(default=None, repr=False, compare=False)

    # parameters -------------------------------------------------------------------------
    def nominal_values(self) -> dict[str, sympy.Rational]:
        """``{name: exact nominal value}`` of every declared parameter, in declaration order.

        Examples
        --------
        >>> pf = from_mapping({"plant": {"num": "K", "den": "s*(T*s + 1)"},
        ...                    "parameters": {"K": 2, "T": 0.5}})
        >>> pf.nominal_values()
        {'K': 2, 'T': 1/2}
        """
        return {k: p.nominal for k, p in self.parameters.items()}

    def box(self) -> dict[str, tuple[sympy.Rational, sympy.Rational]]:
        """``{name: (lo, hi)}`` of the uncertain parameters (``lo < hi``)."""
        return {k: p.interval for k, p in self.parameters.items() if p.uncertain}

    def symbol_box(self) -> dict[sympy.Symbol, tuple[sympy.Rational, sympy.Rational]]:
        """Every declared parameter's symbol with its interval, ``(v, v)`` at nominal for the
        fixed ones (the form :func:`derive.worst_case.box_extremes` takes)."""
        out = {}
        for k, p in self.parameters.items():
            iv = p.interval if p.uncertain else (p.nominal, p.nominal)
            out[self.expressions.symbol(k)] = iv
        return out

    # the nominal plant --------------------------------------------------------------------
    @property
    def nominal_plant(self) -> Plant:
        """The plant at the nominal parameters (exact, den monic): :class:`derive.parse.Plant`."""
        return self._plant

    @property
    def order(self) -> int:
        return self._plant.order

    def as_floats(self) -> tuple[list[float], list[float]]:
        """``(num, den)`` of the nominal plant as floats, highest power first, den monic."""
        return self._plant.as_floats()

    def plant_at(self, values: Mapping[str, Any]) -> tuple[list[float], list[float]]:
        """``(num, den)`` floats (not normalised, leading zeros stripped) at the nominal point
        with ``values`` replacing some parameters.

        Parameters
        ----------
        values : mapping of str to number
            Parameter name -> value (the others at nominal).

        Examples
        --------
        >>> pf = from_mapping({"plant": {"num": "K", "den": "s*(T*s + 1)"},
        ...                    "parameters": {"K": 2, "T": 0.5}})
        >>> pf.as_floats(), pf.plant_at({"T": 1.0})
        (([4.0], [1.0, 2.0, 0.0]), ([2.0], [1.0, 1.0, 0.0]))
        """
        pts = {k: np.asarray([float(v)]) for k, v in values.items()}
        nc, dc, _ = self.coefficients(pts)
        return (np.trim_zeros(nc[0][::-1], "f").tolist(), np.trim_zeros(dc[0][::-1], "f").tolist())

    # generated code ---------------------------------------------------------------------
    def coefficients(self, points: Mapping[str, Any], gains=(0.0, 0.0, 0.0)
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Numerator, denominator and PID-loop coefficients, **constant term first**, at the
        points ``{name: array}`` (missing names at nominal; arrays broadcast to ``N``):
        arrays ``[N, deg + 1]``.  ``gains``: ``(Kp, Ki, Kd)`` numbers or arrays.  Evaluated by
        the code generated from the SymPy coefficients (:func:`_generated`).

        Parameters
        ----------
        points : mapping of str to array_like
            Parameter name -> values (broadcast together; missing names at nominal).
        gains : tuple of float or array_like, optional
            ``(Kp, Ki, Kd)`` of the PID loop (3.19).

        Returns
        -------
        num, den, loop : ndarray
            ``[N, deg + 1]`` each, constant term first.

        Examples
        --------
        The loop polynomial ``s den + num (Kd s^2 + Kp s + Ki)`` (3.19) at two values of ``T``:

        >>> pf = from_mapping({"plant": {"num": "K", "den": "s*(T*s + 1)"},
        ...                    "parameters": {"K": 2, "T": 0.5}})
        >>> num, den, loop = pf.coefficients({"T": np.array([0.25, 1.0])}, gains=(1.0, 0.5, 0.1))
        >>> den.tolist(), loop.tolist()
        ([[0.0, 1.0, 0.25], [0.0, 1.0, 1.0]], [[1.0, 2.0, 1.2, 0.25], [1.0, 2.0, 1.2, 1.0]])
        """
        f, nnum, nden, nloop = _generated(self.expressions)
        args = []
        size = 1
        for k, p in self.parameters.items():
            v = np.asarray(points[k], dtype=float) if k in points else np.asarray(
                float(p.nominal))
            size = max(size, v.size)
            args.append(v)
        unknown = set(points) - set(self.parameters)
        if unknown:
            raise InputError(f"unknown parameter(s) {sorted(unknown)}")
        g = [np.asarray(x, dtype=float) for x in gains]
        size = max([size] + [x.size for x in g])
        out = f(*args, *g)

        def stack(name, n):
            return np.broadcast_to(out[name][..., 0, :], (size, n)).astype(float)

        return stack("num", nnum), stack("den", nden), stack("loop", nloop)

    def canonical(self) -> dict:
        """The file's content in a canonical form (exact numbers as text): its hash keys the
        analysis cache."""
        return {
            "name": self.name,
            "num": self.expressions.num_text, "den": self.expressions.den_text,
            "parameters": {k: [str(p.nominal), None if p.interval is None else
                               [str(v) for v in p.interval]] for k, p in self.parameters.items()},
            "design": None if self.design is None else self.design.to_json(),
            "controller": None if self.controller is None else self.controller.to_json(),
            "analysis": self.analysis.to_json(),
        }

    def digest(self) -> str:
        """sha256 (hex) of :meth:`canonical`: the key of the analysis cache.

        Examples
        --------
        >>> a = from_mapping({"plant": {"num": "1", "den": "s + a"}, "parameters": {"a": 0.1}})
        >>> b = from_mapping({"plant": {"num": "1", "den": "s + a"}, "parameters": {"a": 0.2}})
        >>> len(a.digest()), a.digest() == b.digest()
        (64, False)
        """
        text = json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode("utf-8")).hexdigest()

    def to_json(self) -> dict:
        """The file as JSON-ready values: name, source, expressions, order, parameters, the
        nominal plant as floats, the options."""
        num, den = self.as_floats()
        return {
            "name": self.name, "source": self.source,
            "num": self.expressions.num_text, "den": self.expressions.den_text,
            "order": self.order, "relative_degree": self._plant.relative_degree,
            "parameters": {k: p.to_json() for k, p in self.parameters.items()},
            "uncertain": list(self.box()),
            "nominal": {"num": num, "den": den, "text": str(self._plant)},
            "design_options": None if self.design is None else self.design.to_json(),
            "controller": None if self.controller is None else self.controller.to_json(),
            "analysis_options": self.analysis.to_json(),
            "hidden_factor": self.hidden_factor,
        }


@functools.lru_cache(maxsize=64)
def _generated(pe: dp.PlantExpressions):
    """``(f, n_num, n_den, n_loop)``: the generated function of the plant's and the loop's
    coefficients (constant first) in the parameters and the gains ``_Kp, _Ki, _Kd``: outputs
    ``num``, ``den``, ``loop``, each one row (shape ``broadcast + (1, count)``)."""
    from derive import codegen

    num = list(reversed(pe.num))
    den = list(reversed(pe.den))
    loop = dp.loop_coefficients(pe)
    exprs = {"num": sympy.Matrix([num]), "den": sympy.Matrix([den]),
             "loop": sympy.Matrix([loop])}
    doc = (f"Plant-file coefficients (constant term first) of num = {pe.num_text!r}, "
           f"den = {pe.den_text!r} and of the PID loop s*den + num*(_Kd s^2 + _Kp s + _Ki) "
           "(thesis (3.19)); derive/plantfile.py.")
    gains = dp.gain_symbols()
    arg_docs = {p.name: f"the plant-file parameter {p.name}" for p in pe.symbols}
    arg_docs.update({g.name: f"the PID gain {what}" for g, what in
                     zip(gains, ("K_p (proportional)", "K_i (integral)", "K_d (derivative)"),
                         strict=True)})
    f = codegen.generate("plantfile", exprs, [*pe.symbols, *gains], doc=doc, arg_docs=arg_docs)
    return f, len(num), len(den), len(loop)


# --------------------------------------------------------------------------------------------
# reading and validation


def _fail(source: str, key: str, problem: str) -> InputError:
    return InputError(f"{source}: {key}: {problem}")


def _table(value: Any, source: str, key: str, allowed: tuple[str, ...]) -> dict:
    if not isinstance(value, Mapping):
        raise _fail(source, key, f"expected a table, got {_type(value)}")
    for k in value:
        if k not in allowed:
            hint = ", ".join(allowed)
            raise _fail(source, f"{key}.{k}" if key else k, f"unknown key (known: {hint})")
    return dict(value)


def _type(v: Any) -> str:
    return {bool: "a boolean", str: "text", int: "an integer", float: "a number",
            list: "a list", dict: "a table"}.get(type(v), type(v).__name__)


def _exact(value: Any, source: str, key: str) -> sympy.Rational:
    """An exact finite number from a TOML int or float (its shortest decimal text)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(source, key, f"expected a number, got {_type(value)}")
    if isinstance(value, float) and not math.isfinite(value):
        raise _fail(source, key, f"numbers must be finite, got {value}")
    try:
        return parse_number(repr(value), what="number")
    except InputError as exc:
        raise _fail(source, key, str(exc).removeprefix("number: ")) from None


def _float(value: Any, source: str, key: str) -> float:
    return float(_exact(value, source, key))


def _parameter(name: str, value: Any, source: str) -> Parameter:
    key = f"parameters.{name}"
    if isinstance(value, Mapping):
        t = _table(value, source, key, _PARAM)
        if "nominal" not in t:
            raise _fail(source, key, "needs a nominal value: {nominal = x, interval = [lo, hi]}")
        nominal = _exact(t["nominal"], source, f"{key}.nominal")
        interval = None
        if "interval" in t:
            iv = t["interval"]
            if not isinstance(iv, list) or len(iv) != 2:
                raise _fail(source, f"{key}.interval", "expected two numbers [lo, hi]")
            lo = _exact(iv[0], source, f"{key}.interval")
            hi = _exact(iv[1], source, f"{key}.interval")
            if bool(lo > hi):
                raise _fail(source, f"{key}.interval",
                            f"empty interval: lower {float(lo):g} > upper {float(hi):g}")
            if not bool(lo <= nominal <= hi):
                raise _fail(source, key, f"the nominal value {float(nominal):g} lies outside its "
                            f"interval [{float(lo):g}, {float(hi):g}]")
            interval = (lo, hi)
        return Parameter(name, nominal, interval)
    return Parameter(name, _exact(value, source, key))


def _design(value: Any, source: str, order: int) -> DesignOptions:
    t = _table(value, source, "design", _DESIGN)
    q = None
    if "q" in t:
        if not isinstance(t["q"], list):
            raise _fail(source, "design.q", f"expected a list of numbers, got {_type(t['q'])}")
        q = tuple(_float(v, source, "design.q") for v in t["q"])
        if len(q) != order:
            raise _fail(source, "design.q", f"has {len(q)} entries but the plant has order "
                        f"{order} (one weight per state)")
        if any(v < 0 for v in q):
            raise _fail(source, "design.q", "the weights must be >= 0 (Q positive semidefinite)")
    r = _float(t.get("r", 1.0), source, "design.r")
    if r <= 0:
        raise _fail(source, "design.r", f"must be positive, got {r:g}")
    rule = t.get("lam_rule", "auto")
    if not isinstance(rule, str):
        raise _fail(source, "design.lam_rule", f"expected text, got {_type(rule)}")
    rule = rule.strip()
    from numeric.qrawcp import parse_rule

    try:
        parse_rule(rule, allow_auto=True)
    except InputError as exc:
        raise _fail(source, "design.lam_rule", str(exc)) from None
    delta = _float(t.get("delta", 0.0), source, "design.delta")
    if delta != 0.0 and not rule.startswith("coefficient"):
        raise _fail(source, "design.delta", "applies only to lam_rule = \"coefficient\"")
    return DesignOptions(q, r, rule, delta)


def _controller(value: Any, source: str) -> ControllerSpec:
    t = _table(value, source, "controller", _CONTROLLER)
    for k in ("Kp", "Ki"):
        if k not in t:
            raise _fail(source, f"controller.{k}", "missing (a fixed PID needs Kp and Ki; Kd "
                        "defaults to 0)")
    return ControllerSpec(*(_float(t.get(k, 0.0), source, f"controller.{k}")
                            for k in _CONTROLLER))


def _analysis(value: Any, source: str, params: dict, used: frozenset) -> AnalysisOptions:
    t = _table(value, source, "analysis", _ANALYSIS)
    bounds = t.get("bounds", [])
    if not isinstance(bounds, list) or not all(isinstance(b, str) for b in bounds):
        raise _fail(source, "analysis.bounds", "expected a list of parameter names")
    for b in bounds:
        if b not in params:
            known = ", ".join(params) or "none"
            raise _fail(source, "analysis.bounds", f"unknown parameter {b!r} (declared: {known})")
        if b not in used:
            raise _fail(source, "analysis.bounds", f"parameter {b!r} does not occur in the plant")
    if len(set(bounds)) != len(bounds):
        raise _fail(source, "analysis.bounds", "a parameter is named twice")
    samples = t.get("samples", 4096)
    if isinstance(samples, bool) or not isinstance(samples, int) or not \
            0 <= samples <= MAX_SAMPLES:
        raise _fail(source, "analysis.samples", f"expected an integer in 0..{MAX_SAMPLES}")
    seed = t.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**32:
        raise _fail(source, "analysis.seed", "expected an integer in 0..2^32-1")
    horizon = t.get("horizon")
    if horizon is not None:
        horizon = _float(horizon, source, "analysis.horizon")
        if horizon <= 0:
            raise _fail(source, "analysis.horizon", f"must be positive, got {horizon:g}")
    return AnalysisOptions(tuple(bounds), samples, seed, horizon)


def from_mapping(data: Any, source: str = "<plant file>") -> PlantFile:
    """Validate a parsed plant file (the TOML table) into a :class:`PlantFile`.

    Parameters
    ----------
    data : mapping
        The parsed TOML table (module docstring).
    source : str, optional
        Names the file in messages.

    Returns
    -------
    PlantFile

    Raises
    ------
    InputError
        One line naming the source, the key and the problem (module docstring).

    Examples
    --------
    >>> pf = from_mapping({"plant": {"num": "K", "den": "s*(T*s + 1)"},
    ...                    "parameters": {"K": 2, "T": {"nominal": 0.5, "interval": [0.25, 1]}}})
    >>> pf.order, pf.box()
    (2, {'T': (1/4, 1)})
    >>> from_mapping({"plant": {"num": "1", "den": "s + a"},
    ...               "parameters": {"a": {"nominal": 1, "interval": [2, 3]}}}, "p.toml")
    Traceback (most recent call last):
    ...
    derive.errors.InputError: p.toml: parameters.a: the nominal value 1 lies outside its ...
    """
    top = _table(data, source, "", _TOP)
    name = top.get("name", Path(source).stem)
    if not isinstance(name, str) or not name.strip() or len(name) > 200:
        raise _fail(source, "name", "expected non-empty text of at most 200 characters")
    if "plant" not in top:
        raise _fail(source, "plant", "missing: [plant] with num and den")
    plant = _table(top["plant"], source, "plant", _PLANT)
    for k in _PLANT:
        if k not in plant:
            raise _fail(source, f"plant.{k}", "missing (a polynomial in s and the parameters)")
    raw = top.get("parameters", {})
    if not isinstance(raw, Mapping):
        raise _fail(source, "parameters", f"expected a table, got {_type(raw)}")
    for k in raw:
        try:
            dp.check_name(k, what=f"parameters.{k}")
        except InputError as exc:
            raise InputError(f"{source}: {exc}") from None
    params = {k: _parameter(k, v, source) for k, v in raw.items()}
    try:
        pe = dp.plant_expressions(plant["num"], plant["den"], tuple(params))
        nominal = {k: p.nominal for k, p in params.items()}
        box = {k: p.interval for k, p in params.items() if p.uncertain}
        dp.check_box(pe, nominal, box)
        num, den = pe.substituted(nominal)
        nominal_plant = Plant(tuple(num), tuple(den))
    except InputError as exc:
        msg = str(exc)
        if not msg.startswith(("plant.", "parameters")):
            msg = f"plant: {msg}"
        raise InputError(f"{source}: {msg}") from None
    warnings = []
    used = pe.used
    for k in params:
        if k not in used:
            warnings.append(f"parameter {k} is declared but does not occur in the plant")
    factor = dp.common_factor(pe)
    if factor != 1:
        warnings.append(f"num and den share the factor {factor}: its roots are closed-loop "
                        "poles whatever the PID (a hidden mode)")
    if "design" in top and "controller" in top:
        raise _fail(source, "controller", "give [design] or [controller], not both (the "
                    "controller is used instead of the design)")
    controller = _controller(top["controller"], source) if "controller" in top else None
    design = None if controller is not None else _design(top.get("design", {}), source,
                                                         nominal_plant.order)
    analysis = _analysis(top.get("analysis", {}), source, params, used)
    return PlantFile(name=name.strip(), source=source, expressions=pe, parameters=params,
                     design=design, controller=controller, analysis=analysis,
                     warnings=tuple(warnings), hidden_factor=str(factor), _plant=nominal_plant)


def read_bytes(path: str | Path) -> bytes:
    """The bytes of the plant file (a regular file, symlinks followed, at most
    :data:`MAX_FILE_BYTES`); one :class:`InputError` line otherwise.

    Parameters
    ----------
    path : str or path-like
        The plant file.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     file = Path(d) / "p.toml"
    ...     _ = file.write_text("[plant]")
    ...     read_bytes(file)
    b'[plant]'
    """
    source = str(path)
    try:
        st = os.stat(path)
        if stat.S_ISDIR(st.st_mode):
            raise InputError(f"{source}: is a folder, not a plant file")
        if not stat.S_ISREG(st.st_mode):
            raise InputError(f"{source}: not a regular file")
        if st.st_size > MAX_FILE_BYTES:
            raise InputError(f"{source}: larger than {MAX_FILE_BYTES} bytes: not a plant file")
        with open(path, "rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise InputError(f"{source}: file not found") from None
    except OSError as exc:
        raise InputError(f"{source}: cannot read: {exc.strerror or exc}") from None
    if len(data) > MAX_FILE_BYTES:
        raise InputError(f"{source}: larger than {MAX_FILE_BYTES} bytes: not a plant file")
    return data


def load(path: str | Path) -> PlantFile:
    """Read and validate the plant file at ``path`` (:func:`from_mapping`).

    Parameters
    ----------
    path : str or path-like
        The plant file (TOML, module docstring).

    Returns
    -------
    PlantFile

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     file = Path(d) / "motor.toml"
    ...     _ = file.write_text('[plant]\\nnum = "K"\\nden = "s + a"\\n'
    ...                         '[parameters]\\nK = 2\\na = 1\\n')
    ...     load(file).as_floats()
    ([2.0], [1.0, 1.0])
    """
    source = str(path)
    data = read_bytes(path)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{source}: not UTF-8 text") from None
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{source}: not valid TOML: {exc}") from None
    return from_mapping(table, source)
