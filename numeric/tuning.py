"""Tuning rules stored as data (``numeric/rules/*.toml``) and one evaluator.

Thesis Chapter 2: Ziegler-Nichols method 1 and 2 (Tables 2.1, 2.2), Cohen-Coon (Table 2.3),
Chien-Hrones-Reswick set-point rules (Tables 2.4, 2.5), IMC-PID (2.20); Chapter 3's comparison
rules: Skogestad's SIMC and the LQR-PID of Ghosh et al. (dominant-pole rule, computed by
:mod:`numeric.qrawcp`).

Every rule file holds one family (``[[rule]]`` entries) with: ``name``, ``title``, ``artifact``,
``citation`` (list), ``model``/``model_text``, ``parameters`` (and ``optional`` ones),
optional ``aliases``, ``symbols`` (display names, e.g. Table 2.3's ``G_p``), ``coefficients``
(``num``/``den`` lists accepted for named coefficients), ``kind`` (``formula``, or
``qrawcp-dominant`` for the LQR-PID computed by :mod:`numeric.qrawcp`), ``structure`` (``ideal``:
``Kp (1 + 1/(Ti s) + Td s)``; ``parallel``: ``Kp + Ki/s + Kd s``; ``series``: ``Kc (1 + 1/(tauI
s))(1 + tauD s)``), ``default_variant``, ``notes``, ``[[rule.range]]`` validity constraints
(``quantity`` = a parameter, ``p/q``, ``p-q`` or ``p+q``; ``min``/``max`` with
``include_min``/``include_max`` (default true), ``nonzero``, optional ``controllers``, and the
``source`` of the range), and ``[rule.variants.<name>.<controller>]`` tables whose entries are
terms ``{form = ..., <constants>}`` (forms: :data:`derive.rules_algebra.FORMS`).  Where the
thesis prints a rule differently from the cited source, the file has a ``printed`` variant (the
data Tables 2.1-2.5 are rendered from) and a ``classical`` (or ``corrected``) one.

:func:`evaluate` returns the parallel-form gains of ``Kp + Ki/s + Kd s`` together with the
equivalent ``Ti = Kp/Ki`` and ``Td = Kd/Kp``; it refuses (``InputError``) a plant outside the
rule's range.  Evaluation is SymPy -> :func:`derive.codegen.generate` (``math`` backend, no
CSE) of the stored formulas (cached).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import sympy as sp

from derive import rules_algebra as ra
from derive.errors import InputError
from numeric.validate import finite_real

__all__ = ["CONTROLLER_TYPES", "KINDS", "RULES_DIR", "Range", "Rule", "Variant", "evaluate",
           "get_rule", "ideal_to_parallel", "load_rules", "parallel", "series_to_parallel"]

RULES_DIR = Path(__file__).with_name("rules")
CONTROLLER_TYPES = ("P", "PI", "PD", "PID")
STRUCTURE_TERMS = {
    "ideal": ("Kp", "Ti", "Td"),
    "parallel": ("Kp", "Ki", "Kd"),
    "series": ("Kc", "tauI", "tauD"),
}
KINDS = ("formula", "qrawcp-dominant")


@dataclass(frozen=True)
class Range:
    """One validity constraint of a rule (with its source)."""

    quantity: str
    min: float | None = None
    max: float | None = None
    include_min: bool = True
    include_max: bool = True
    nonzero: bool = False
    controllers: tuple[str, ...] = ()
    source: str = ""

    def text(self) -> str:
        """The constraint as text, e.g. ``0.1 <= L/T <= 1``."""
        parts = []
        if self.min is not None:
            parts.append(f"{self.min:g} {'<=' if self.include_min else '<'} ")
        parts.append(self.quantity)
        if self.max is not None:
            parts.append(f" {'<=' if self.include_max else '<'} {self.max:g}")
        if self.nonzero:
            parts.append(" != 0")
        return "".join(parts)

    def value(self, values: dict[str, float]) -> float:
        """The constrained quantity (a name, or ``x/y``, ``x-y``, ``x+y`` of two names) at the
        plant.

        Parameters
        ----------
        values : dict
            ``{name: value}`` of the plant parameters.
        """
        q = self.quantity
        for op in "/-+":
            if op in q:
                x, y = (values[p] for p in q.split(op))
                if op == "/":
                    if y == 0:
                        return math.nan
                    return x / y
                return x - y if op == "-" else x + y
        return values[q]

    def holds(self, v: float) -> bool:
        """Whether the value ``v`` of the quantity satisfies the constraint (``nan`` never does).

        Parameters
        ----------
        v : float
            The value of the quantity (:meth:`value`).
        """
        if math.isnan(v):
            return False
        if self.nonzero and v == 0:
            return False
        if self.min is not None and (v < self.min or (v == self.min and not self.include_min)):
            return False
        if self.max is not None and (v > self.max or (v == self.max and not self.include_max)):
            return False
        return True


@dataclass(frozen=True)
class Variant:
    name: str
    source: str
    controllers: dict[str, dict[str, dict]]


@dataclass(frozen=True)
class Rule:
    """A tuning rule loaded from ``numeric/rules/<family>.toml``."""

    name: str
    family: str
    title: str
    artifact: str
    citation: tuple[str, ...]
    model: str
    model_text: str
    parameters: tuple[str, ...]
    optional: tuple[str, ...]
    structure: str
    default_variant: str
    variants: dict[str, Variant]
    ranges: tuple[Range, ...]
    kind: str = "formula"
    aliases: tuple[str, ...] = ()
    coefficients: dict[str, tuple[str, ...]] = field(default_factory=dict)
    symbols: dict[str, str] = field(default_factory=dict)
    notes: str = ""
    file: str = ""

    # --- data access ------------------------------------------------------------------------
    def variant(self, variant: str | None = None) -> Variant:
        """The variant called ``variant`` (the default when ``None``); InputError for an unknown
        one.

        Parameters
        ----------
        variant : str, optional
            ``"printed"``, ``"classical"``, ``"corrected"``, ... as the rule's file lists them.
        """
        name = variant or self.default_variant
        if name not in self.variants:
            raise InputError(
                f"rule {self.name} has no variant {name!r} (variants: {', '.join(self.variants)})"
            )
        return self.variants[name]

    def controllers(self, variant: str | None = None) -> tuple[str, ...]:
        """The controller types (``"P"``, ``"PI"``, ``"PID"``, ...) the variant defines.

        Parameters
        ----------
        variant : str, optional
            The variant (the default when ``None``).
        """
        return tuple(self.variant(variant).controllers)

    def terms(self, controller: str, variant: str | None = None) -> dict[str, dict]:
        """The stored term specs ``{term: {form, constants}}`` of one controller type.

        Parameters
        ----------
        controller : str
            ``"P"``, ``"PI"``, ``"PD"`` or ``"PID"``.
        variant : str, optional
            The variant (the default when ``None``).
        """
        v = self.variant(variant)
        if controller not in v.controllers:
            raise InputError(
                f"rule {self.name} ({v.name}) has no {controller!r} controller "
                f"(has: {', '.join(v.controllers)})"
            )
        return v.controllers[controller]

    def expressions(self, controller: str, variant: str | None = None) -> dict[str, sp.Expr]:
        """SymPy expressions of the terms (``oo`` for an absent integral, ``nan`` for '-').

        Parameters
        ----------
        controller : str
            ``"P"``, ``"PI"``, ``"PD"`` or ``"PID"``.
        variant : str, optional
            The variant (the default when ``None``).
        """
        return {t: ra.build(spec) for t, spec in self.terms(controller, variant).items()}

    def label(self, controller: str, term: str, variant: str | None = None) -> str:
        """The term as the thesis prints it (rendered from the data), e.g. ``0.85 T_c``.

        Parameters
        ----------
        controller : str
            ``"P"``, ``"PI"``, ``"PD"`` or ``"PID"``.
        term : str
            The term (``"Kp"``, ``"Ti"``, ``"Td"``, ...).
        variant : str, optional
            The variant (the default when ``None``).

        Examples
        --------
        >>> get_rule("zn1").label("PID", "Kp")
        '1.2/a'
        """
        return ra.render(self.terms(controller, variant)[term], self.symbols)

    def range_text(self) -> str:
        """The rule's validity ranges as text, joined by ``"; "``."""
        return "; ".join(r.text() for r in self.ranges)

    # --- validation -------------------------------------------------------------------------
    def expand_coefficients(self, plant: dict) -> dict:
        """``num``/``den`` coefficient lists -> the rule's named coefficients (if it has them).

        The IMC rule takes ``num = [a0, a1]``, ``den = [b0, b1, b2]`` for (2.9), highest power
        first; shorter lists are padded with leading zeros (``num = [1]`` is ``a0 = 0, a1 = 1``).

        Parameters
        ----------
        plant : dict
            The plant parameters by name, possibly with ``num``/``den`` lists.
        """
        if not self.coefficients or not ({"num", "den"} & set(plant)):
            return plant
        plant = dict(plant)
        named = [n for names in self.coefficients.values() for n in names if n in plant]
        if named:
            raise InputError(f"{self.name}: give either num/den or {', '.join(named)}, not both")
        for key, names in self.coefficients.items():
            if key not in plant:
                raise InputError(f"{self.name}: num and den go together (missing {key})")
            seq = plant.pop(key)
            if isinstance(seq, (str, bytes)) or not hasattr(seq, "__len__"):
                raise InputError(f"{self.name}: {key} must be a list of coefficients")
            seq = list(seq)
            if len(seq) > len(names):
                raise InputError(
                    f"{self.name}: {key} has {len(seq)} coefficients; the rule's model "
                    f"({self.model_text}) takes at most {len(names)}"
                )
            seq = [0.0] * (len(names) - len(seq)) + seq
            plant.update(zip(names, seq, strict=True))
        return plant

    def check(self, controller: str, variant: str | None = None, **plant) -> dict[str, float]:
        """Validate plant parameters (types, presence, validity ranges); return them as floats.

        Parameters
        ----------
        controller : str
            ``"P"``, ``"PI"``, ``"PD"`` or ``"PID"``.
        variant : str, optional
            The variant (the default when ``None``).
        **plant : float
            The plant parameters by name.
        """
        plant = self.expand_coefficients(plant)
        needed = list(self.parameters)
        if self.kind == "formula":
            exprs = self.expressions(controller, variant).values()
            used = set().union(*(e.free_symbols for e in exprs))
            for name, sym in ra.PLANT_SYMBOLS.items():
                if sym in used and name not in needed:
                    needed.append(name)
        allowed = set(needed) | set(self.optional)
        unknown = sorted(set(plant) - allowed)
        if unknown:
            raise InputError(
                f"{self.name}: unknown plant parameter {unknown[0]!r} (expects {', '.join(needed)})"
            )
        missing = [p for p in needed if p not in plant]
        if missing:
            extra = [p for p in missing if p not in self.parameters]
            hint = (
                f" ({variant or self.default_variant} {controller} formula contains "
                f"{', '.join(extra)})" if extra else ""
            )
            raise InputError(f"{self.name} needs {', '.join(missing)}{hint}")
        values: dict[str, float] = {}
        for p in needed:
            if self.kind != "formula" and p in ("num", "den"):
                continue
            values[p] = finite_real(plant[p], f"{self.name}: {p}")
        for rng in self.ranges:
            if rng.controllers and controller not in rng.controllers:
                continue
            v = rng.value(values)
            if not rng.holds(v):
                raise InputError(
                    f"{self.name}: {rng.quantity} = {v:.6g} is outside the rule's range "
                    f"{rng.text()} ({rng.source})"
                )
        return values


# --- loading -------------------------------------------------------------------------------
def _bad(file: str, msg: str) -> ValueError:
    return ValueError(f"rule file {file}: {msg}")


def _parse_rule(entry: dict, family: str, file: str) -> Rule:
    name = entry.get("name")
    if not name:
        raise _bad(file, "a rule without a name")
    kind = entry.get("kind", "formula")
    if kind not in KINDS:
        raise _bad(file, f"{name}: unknown kind {kind!r}")
    structure = entry.get("structure", "")
    if structure not in STRUCTURE_TERMS:
        raise _bad(file, f"{name}: unknown structure {structure!r}")
    for key in ("title", "citation", "parameters", "default_variant", "variants"):
        if key not in entry:
            raise _bad(file, f"{name}: missing {key}")
    variants = {}
    for vname, vdata in entry["variants"].items():
        vdata = dict(vdata)
        source = vdata.pop("source", "")
        if kind == "formula":
            ctrls = {}
            for ctrl, terms in vdata.items():
                if ctrl not in CONTROLLER_TYPES:
                    raise _bad(file, f"{name}/{vname}: unknown controller type {ctrl!r}")
                if set(terms) != set(STRUCTURE_TERMS[structure]):
                    raise _bad(file, f"{name}/{vname}/{ctrl}: terms must be "
                               f"{STRUCTURE_TERMS[structure]}")
                for spec in terms.values():
                    ra.build(spec)  # validates form and constants
                ctrls[ctrl] = dict(terms)
        else:
            ctrls = {c: {} for c in vdata.get("controllers", ["PID"])}
        variants[vname] = Variant(vname, source, ctrls)
    if entry["default_variant"] not in variants:
        raise _bad(file, f"{name}: default variant {entry['default_variant']!r} not defined")
    params = tuple(entry["parameters"])
    optional = tuple(entry.get("optional", ()))
    ranges = []
    for r in entry.get("range", []):
        rng = Range(
            quantity=r["quantity"], min=r.get("min"), max=r.get("max"),
            include_min=r.get("include_min", True), include_max=r.get("include_max", True),
            nonzero=r.get("nonzero", False), controllers=tuple(r.get("controllers", ())),
            source=r.get("source", ""),
        )
        names = rng.quantity.replace("/", " ").replace("-", " ").replace("+", " ").split()
        if not names or any(n not in params for n in names) or not rng.source:
            raise _bad(file, f"{name}: range {rng.quantity!r} needs known parameters and a source")
        ranges.append(rng)
    return Rule(
        name=name, family=family, title=entry["title"], artifact=entry.get("artifact", ""),
        citation=tuple(entry["citation"]), model=entry.get("model", ""),
        model_text=entry.get("model_text", ""), parameters=params, optional=optional,
        structure=structure, default_variant=entry["default_variant"], variants=variants,
        ranges=tuple(ranges), kind=kind, aliases=tuple(entry.get("aliases", ())),
        coefficients={k: tuple(v) for k, v in entry.get("coefficients", {}).items()},
        symbols=dict(entry.get("symbols", {})),
        notes=entry.get("notes", ""), file=file,
    )


@cache
def _load(directory: str) -> dict[str, Rule]:
    rules: dict[str, Rule] = {}
    for path in sorted(Path(directory).glob("*.toml")):
        with path.open("rb") as fh:
            data = tomllib.load(fh)
        family = data.get("family", path.stem)
        for entry in data.get("rule", []):
            rule = _parse_rule(entry, family, path.name)
            if rule.name in rules:
                raise _bad(path.name, f"rule {rule.name} defined twice")
            rules[rule.name] = rule
    return rules


def load_rules(directory: str | Path | None = None) -> dict[str, Rule]:
    """All rules, by name (cached per directory; default ``numeric/rules``).

    Parameters
    ----------
    directory : str or Path, optional
        The folder of rule files (``numeric/rules`` when ``None``).
    """
    return dict(_load(str(directory or RULES_DIR)))


@cache
def _aliases(directory: str) -> dict[str, str]:
    out = {}
    for rule in _load(directory).values():
        for a in (rule.name, *rule.aliases):
            if a in out:
                raise ValueError(f"rule name or alias {a!r} used twice")
            out[a] = rule.name
    return out


def get_rule(name: str) -> Rule:
    """The rule called ``name`` (or one of its ``aliases``, e.g. ``imc`` for ``imc_pid``).

    Parameters
    ----------
    name : str
        The rule's name or one of its aliases.
    """
    rules = _load(str(RULES_DIR))
    key = _aliases(str(RULES_DIR)).get(name) if isinstance(name, str) else None
    if key is None:
        raise InputError(f"unknown tuning rule {name!r} (rules: {', '.join(sorted(rules))})")
    return rules[key]


# --- evaluation ----------------------------------------------------------------------------
#: what each plant parameter of :data:`derive.rules_algebra.PLANT_SYMBOLS` is (the generated
#: rule functions' argument documentation)
PLANT_DOCS = {
    "K": "plant gain K of the FOPDT model K e^(-L s)/(T s + 1)", "T": "time constant T (s)",
    "L": "dead time L (s)", "Kc": "ultimate gain Kc (Ziegler-Nichols 2)",
    "Tc": "ultimate period Tc (s)", "a0": "plant denominator coefficient a0 (IMC, (2.20))",
    "a1": "plant denominator coefficient a1", "b0": "plant coefficient b0",
    "b1": "plant coefficient b1", "b2": "plant coefficient b2",
    "lam": "IMC filter time constant lambda (s)", "k": "SIMC plant gain k",
    "theta": "SIMC effective delay theta (s)", "tau1": "SIMC dominant time constant tau1 (s)",
    "tau2": "SIMC second time constant tau2 (s)",
    "tau_c": "SIMC closed-loop time constant tau_c (s)",
}


@cache
def _compiled(rule: str, variant: str, controller: str):
    r = get_rule(rule)
    exprs = r.expressions(controller, variant)
    syms = sorted(set().union(*(e.free_symbols for e in exprs.values())), key=str)
    names = {s: n for n, s in ra.PLANT_SYMBOLS.items()}
    args = [names[s] for s in syms]
    from derive import codegen

    defined = {term: e for term, e in exprs.items() if not e.has(sp.nan)}
    fn = codegen.generate("tuning_rule", defined, syms, backend="math", cse=False,
                          doc=f"Tuning rule {rule} ({variant}), {controller} terms.",
                          arg_docs={s.name: PLANT_DOCS[names[s]] for s in syms})
    return args, {term: (None if term not in defined else fn) for term in exprs}


def ideal_to_parallel(Kp: float, Ti: float, Td: float) -> dict[str, float]:
    """``Kp (1 + 1/(Ti s) + Td s)`` (ideal form (2.1)) -> ``Kp + Ki/s + Kd s`` (2.5).

    Parameters
    ----------
    Kp, Ti, Td : float
        The ideal-form gain and time constants.

    Examples
    --------
    >>> ideal_to_parallel(2.0, 4.0, 0.5)
    {'Kp': 2.0, 'Ki': 0.5, 'Kd': 1.0, 'Ti': 4.0, 'Td': 0.5}
    """
    Ki = 0.0 if math.isinf(Ti) else Kp / Ti
    return {"Kp": Kp, "Ki": Ki, "Kd": Kp * Td, "Ti": Ti, "Td": Td}


def parallel(Kp: float, Ki: float, Kd: float) -> dict[str, float]:
    """Parallel gains with the equivalent ideal-form ``Ti = Kp/Ki``, ``Td = Kd/Kp``.

    Parameters
    ----------
    Kp, Ki, Kd : float
        The parallel gains.
    """
    Ti = math.inf if Ki == 0 else Kp / Ki
    Td = (0.0 if Kd == 0 else math.inf) if Kp == 0 else Kd / Kp
    return {"Kp": Kp, "Ki": Ki, "Kd": Kd, "Ti": Ti, "Td": Td}


def series_to_parallel(Kc: float, tauI: float, tauD: float) -> dict[str, float]:
    """Series PID ``Kc (1 + 1/(tauI s)) (1 + tauD s)`` -> parallel ``Kp + Ki/s + Kd s``.

    Expanding: ``Kc (1 + tauD/tauI) + (Kc/tauI)/s + Kc tauD s``, so ``Kp = Kc (1 + tauD/tauI)``,
    ``Ki = Kc/tauI``, ``Kd = Kc tauD``; the ideal-form equivalents are ``Ti = tauI + tauD`` and
    ``Td = tauI tauD/(tauI + tauD)`` (Skogestad 2003; thesis (2.1)-(2.3)).

    Parameters
    ----------
    Kc, tauI, tauD : float
        The series-form gain and time constants.

    Examples
    --------
    >>> series_to_parallel(2.0, 4.0, 1.0)
    {'Kp': 2.5, 'Ki': 0.5, 'Kd': 2.0, 'Ti': 5.0, 'Td': 0.8}
    """
    if not (tauI > 0 and tauD >= 0):
        raise InputError(f"series PID needs tauI > 0 and tauD >= 0, got {tauI}, {tauD}")
    return {
        "Kp": Kc * (1 + tauD / tauI),
        "Ki": Kc / tauI,
        "Kd": Kc * tauD,
        "Ti": tauI + tauD,
        "Td": tauI * tauD / (tauI + tauD),
    }


def evaluate(rule: str, controller: str = "PID", variant: str | None = None, **plant) -> dict:
    """Gains of ``rule`` for one controller type: ``dict(Kp, Ki, Kd, Ti, Td)`` (floats).

    ``controller`` is ``P``, ``PI``, ``PD`` or ``PID``; ``variant`` ``None`` means the rule's
    default (the cited or corrected rule, never the misprint).  For compatibility with the
    ``evaluate(rule_name, variant, **plant)`` contract, a variant name given in place of the
    controller is read as the variant (controller ``PID``).  Plant parameters by name:
    FOPDT ``K, T, L``; ZN2 ``Kc, Tc``; IMC ``a0, a1, b0, b1, b2, lam`` (or ``num = [a0, a1],
    den = [b0, b1, b2], lam``); SIMC ``k, theta, tau1, tau2, tau_c``; LQR-PID ``num, den, M``
    and optional ``q, r``.  Controller names are case-insensitive (``"pid"``).
    Raises ``InputError`` for an unknown rule/variant/controller, missing or non-finite
    parameters, or a plant outside the rule's validity range.

    Parameters
    ----------
    rule : str
        The rule's name or alias (``"zn1"``, ``"cohen_coon"``, ``"imc"``, ...).
    controller : str, optional
        ``"P"``, ``"PI"``, ``"PD"`` or ``"PID"`` (case-insensitive), or a variant's name.
    variant : str, optional
        The variant (the rule's default when ``None``).
    **plant : float or list
        The plant parameters by name (see above).

    Returns
    -------
    dict
        ``{"Kp", "Ki", "Kd", "Ti", "Td"}``.

    Examples
    --------
    Ziegler-Nichols' step-response rule for ``K = 1, T = 10, L = 1`` (``a = K L/T = 0.1``):

    >>> {k: round(v, 4) for k, v in evaluate("zn1", "PID", K=1.0, T=10.0, L=1.0).items()}
    {'Kp': 12.0, 'Ki': 6.0, 'Kd': 6.0, 'Ti': 2.0, 'Td': 0.5}
    """
    r = get_rule(rule)
    if not isinstance(controller, str):
        raise InputError(f"controller type must be one of {', '.join(CONTROLLER_TYPES)}")
    if variant is None and controller.upper() not in CONTROLLER_TYPES and controller in r.variants:
        controller, variant = "PID", controller
    controller = controller.upper()
    variant = r.variant(variant).name
    if controller not in r.controllers(variant):
        raise InputError(f"rule {r.name} ({variant}) has no {controller!r} controller")
    plant = r.expand_coefficients(plant)
    values = r.check(controller, variant, **plant)
    if r.kind == "qrawcp-dominant":
        return _evaluate_qrawcp(r, controller, plant)
    args, funcs = _compiled(r.name, variant, controller)
    raw = {}
    for term, f in funcs.items():
        raw[term] = math.nan if f is None else float(f(*(values[a] for a in args))[term])
    if r.structure == "ideal":
        Ti = math.inf if math.isnan(raw["Ti"]) else raw["Ti"]
        Td = 0.0 if math.isnan(raw["Td"]) else raw["Td"]
        return ideal_to_parallel(raw["Kp"], Ti, Td)
    if r.structure == "parallel":
        return parallel(raw["Kp"], raw["Ki"], raw["Kd"])
    return series_to_parallel(raw["Kc"], raw["tauI"], raw["tauD"])


def _evaluate_qrawcp(r: Rule, controller: str, plant: dict) -> dict:
    try:
        from numeric import qrawcp
    except ModuleNotFoundError as exc:  # written by another module owner; optional here
        if exc.name not in ("numeric.qrawcp",):
            raise
        raise InputError(f"rule {r.name} needs numeric.qrawcp, which is not available") from exc
    res = qrawcp.design(
        plant["num"], plant["den"], q=plant.get("q"), r=plant.get("r", 1.0),
        lam_rule=f"dominant:{plant['M']}", pi=(controller == "PI"),
    )
    return parallel(float(res.Kp), float(res.Ki), float(res.Kd))
