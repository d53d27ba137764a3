"""Printed claims: load and validate ``reports/claims/<chapter>.toml``.

A claim is one number the thesis prints (``../shared/DESIGN.md``, "Printed claims and the
ledger"; file format in ``docs/architecture.md``, tolerance policy in
``docs/tolerance-policy.md``)::

    [defaults]
    basis = "computed"             # also allowed here: quantity, tolerance, scale, kind

    [[claim]]
    id = "T3.1/ex1/proposed/ref/ISE"
    artifact = "Table 3.1"
    printed = 3.361e-1             # as printed; the strings "inf" / "-inf" are allowed
    scale = 1e-4                   # optional: the claim's true value is printed * scale
    quantity = "index"             # the kind of quantity: its tolerance follows the policy
    decimals = 4                   # optional: the place of the last printed digit, when the
                                   # number has trailing zeros TOML cannot keep (0.3360)
    tolerance = {rel = 0.005}      # optional with a quantity: departs from the policy, so ...
    tolerance_reason = "..."       # ... it must say why
    basis = "computed"             # computed | as-printed-formula | fitted | by-construction |
                                   # input
    basis_note = "..."             # which parameter was fitted / which input it is (required
                                   # for fitted and by-construction)
    group = "T3.1/ex1/proposed/ref"  # optional: the claims of one computation (default: the
                                   # id without its last component)
    kind = "computed"              # "hardware" or "not-reproducible": no computation can give it
    diagnosis = "..."              # why it does not reproduce (required for hardware /
                                   # not-reproducible claims)
    settings = {horizon = {value = 20.0, reason = "not printed; responses settle by 10 s"}}
    note = "..."                   # optional free text

Tolerances compare the regenerated value with the true value ``printed * scale``: ``abs`` is in
the units of that value (the units the study computes in), ``rel`` is relative to it.

**Tolerance policy** (:data:`QUANTITIES`, :func:`policy_tolerance`): a claim's tolerance follows
from its ``quantity`` and its printed digits; an explicit ``tolerance`` that differs from the
policy needs a ``tolerance_reason``.  A claim without a quantity must give a tolerance (there is
no policy to derive it from; the claims-hygiene test requires a quantity of every computable
claim of the project's files).

**Basis** (:data:`BASES`): what an agreement would mean.  Only ``computed`` agreement counts as
reproduced in the summaries (:mod:`reports.ledger`).  A file without a ``basis`` default and a
claim without its own basis get ``computed`` (the claims-hygiene test requires the project's files
to declare it); a study that declares a basis for a value must agree with the claim (the ledger
checks it).

Any other key is an error (a typo guard); so are duplicate ids, a missing ``id``/``artifact``/
``printed``, a bad tolerance, kind, basis, quantity or setting.  Errors are :class:`ClaimsError`
(an :class:`~derive.errors.InputError`) naming the file and the claim.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from decimal import Decimal
from pathlib import Path
from typing import Any

from derive.errors import InputError

KINDS = ("computed", "hardware", "not-reproducible")

#: What an agreement with the printed number would mean (``docs/tolerance-policy.md``).
BASES = {
    "computed": "an independent computation",
    "as-printed-formula": "the printed formula evaluated, though the project shows it is wrong",
    "fitted": "a free parameter was chosen to match these numbers (basis_note says which)",
    "by-construction": "the value is an input of its own computation (basis_note says which)",
    "input": "data the thesis gives, echoed from what the computation uses",
}
#: Bases whose claims must say in ``basis_note`` which parameter or input it is.
NOTED_BASES = ("fitted", "by-construction")

#: The tolerance policy: kind of quantity -> (rel, whether half a unit of the last printed digit
#: is also allowed).  ``exact`` is floating-point round-off only.
QUANTITIES = {
    "exact": "counts, integers, strings, verdicts, formulas, infinities, structural zeros, exact "
             "arithmetic and echoed data: floating-point round-off only (rel 1e-9; abs 1e-12 "
             "at zero)",
    "rounded": "a value computed from exact data by a stated computation (algebra, a stated "
               "design, a root or eigenvalue, a unit conversion) and printed rounded: half a "
               "unit of the last printed digit (less 1 ppm, so that an exact tie is not accepted)",
    "propagated": "a value the thesis computes from its own rounded intermediate numbers: rel "
                  "5e-4 (the rounding of 4-figure intermediates) or half a unit of the last "
                  "printed digit, whichever is larger",
    "index": "a performance index, response spec or margin of a simulation or numerical "
             "procedure whose solver, step, horizon or filter the thesis does not state: rel "
             "1e-2 or half a unit of the last printed digit, whichever is larger",
    "figure": "a value read off a figure: rel 5e-2 or half a unit of the last printed digit, "
              "whichever is larger",
}
_POLICY_REL = {"rounded": 0.0, "propagated": 5e-4, "index": 1e-2, "figure": 5e-2}
#: Quantities whose claims are grouped by table row by default (:func:`default_group`).
GROUPED_QUANTITIES = ("index", "figure")
#: Half a unit of the last printed digit, less a guard of one part in 10^6: an exact tie (1/8 =
#: 0.125 printed as 0.13) is never accepted, whichever way floating-point round-off falls.
HALF_UNIT = 0.5 * (1.0 - 1e-6)
EXACT_REL = 1e-9
EXACT_ABS_AT_ZERO = 1e-12
#: Two tolerances are the same policy when their widths at the claim's value agree this well.
_SAME = 1e-5

CLAIM_KEYS = {
    "id", "artifact", "printed", "scale", "tolerance", "kind", "diagnosis", "settings", "note",
    "basis", "basis_note", "quantity", "decimals", "tolerance_reason", "group",
}
DEFAULT_KEYS = {"tolerance", "scale", "kind", "basis", "quantity"}

CLAIMS_DIR = Path(__file__).resolve().parent / "claims"
CHAPTER_FILE = re.compile(r"ch(\d+|[A-Z])")


class ClaimsError(InputError):
    """An invalid claims file (the message names the file and the claim)."""


@dataclass(frozen=True)
class Claim:
    """One printed claim (validated)."""

    id: str
    artifact: str
    printed: float | int | str
    tolerance: dict
    scale: float = 1.0
    kind: str = "computed"
    diagnosis: str = ""
    settings: dict = field(default_factory=dict)
    note: str = ""
    chapter: str = ""
    source: str = ""
    basis: str = "computed"
    basis_note: str = ""
    quantity: str | None = None
    decimals: int | None = None
    tolerance_reason: str = ""
    group: str = ""

    @property
    def value(self) -> float | str:
        """The claim's true value ``printed * scale`` (a float, or a non-numeric printed string)."""
        x = as_number(self.printed)
        if x is None:
            return self.printed
        return x * self.scale if self.scale != 1.0 else x

    @property
    def computable(self) -> bool:
        return self.kind == "computed"

    @property
    def group_id(self) -> str:
        """The claims of one computation (:func:`default_group`), or ``group`` if the claims
        file gives it."""
        return self.group or default_group(self.id, self.quantity)

    @property
    def policy(self) -> dict | None:
        """The tolerance the policy gives this claim (``None`` without a quantity)."""
        if self.quantity is None:
            return None
        return policy_tolerance(self.quantity, self.printed, self.scale, self.decimals)


def default_group(claim_id: str, quantity: str | None = None) -> str:
    """The default group of a claim: for the wide tolerances of simulations and figures
    (:data:`GROUPED_QUANTITIES`, and claims without a quantity) the id without its last
    component, ``T4.2/ex2/ZN/ref/IAE`` -> ``T4.2/ex2/ZN/ref`` (one simulation's index set, one
    table row); for values held to their printed digits the claim itself (a coincidence within
    the rounding of 4-6 digits is negligible; a claims file may still declare a ``group``)."""
    if quantity is not None and quantity not in GROUPED_QUANTITIES:
        return claim_id
    return claim_id.rsplit("/", 1)[0] if "/" in claim_id else claim_id


def as_number(x: Any) -> float | None:
    """``x`` as a float: numbers, and the strings ``inf``/``-inf``/``+inf``; else ``None``."""
    if isinstance(x, bool) or x is None:
        return None
    if isinstance(x, (int, float)):
        return float(x)
    if isinstance(x, str) and x.strip().lower() in ("inf", "+inf", "-inf", "infinity", "-infinity"):
        return float(x.strip().lower())
    return None


def printed_decimals(printed: Any) -> int | None:
    """The place of the last printed digit as a count of decimals (``round``'s ``ndigits``):
    ``0.3361`` -> 4, ``2621.8`` -> 1, ``2`` -> 0, ``1.5857e7`` -> -3; ``None`` for strings and
    infinities.  Trailing zeros are not kept by TOML: a claim gives ``decimals`` for them."""
    x = as_number(printed)
    if x is None or not math.isfinite(x):
        return None
    if x == 0:
        return 0
    return -Decimal(repr(x)).normalize().as_tuple().exponent


def half_unit(printed: Any, scale: float = 1.0, decimals: int | None = None) -> float | None:
    """Half a unit of the last printed digit less a guard of 1 ppm (:data:`HALF_UNIT`), in the
    units of ``printed * scale``: the regenerated value reproduces if it rounds to the printed
    digits, and an exact tie (1/8 = 0.125 printed 0.13) is not decided by floating-point luck."""
    d = printed_decimals(printed) if decimals is None else decimals
    if d is None:
        return None
    return HALF_UNIT * 10.0 ** (-d) * scale


def policy_tolerance(quantity: str, printed: Any, scale: float = 1.0,
                     decimals: int | None = None) -> dict:
    """The tolerance the policy (:data:`QUANTITIES`) gives a printed number of this kind."""
    if quantity not in QUANTITIES:
        raise ValueError(f"unknown quantity {quantity!r}")
    x = as_number(printed)
    if x is None or not math.isfinite(x):
        return {"abs": 0.0}  # strings and infinities compare exactly
    if quantity == "exact":
        return {"rel": EXACT_REL} if x != 0 else {"abs": EXACT_ABS_AT_ZERO}
    tol = {"abs": half_unit(printed, scale, decimals)}
    if _POLICY_REL[quantity]:
        tol["rel"] = _POLICY_REL[quantity]
    return tol


def width(tolerance: dict, value: Any) -> float:
    """The half-width ``max(abs, rel |value|)`` a tolerance allows at ``value``."""
    x = as_number(value)
    x = 0.0 if x is None or not math.isfinite(x) else abs(x)
    return max(tolerance.get("abs", 0.0), tolerance.get("rel", 0.0) * x)


def same_tolerance(a: dict, b: dict, value: Any) -> bool:
    """Whether two tolerances allow the same width at ``value`` (strings and infinities always
    compare exactly, whatever the tolerance)."""
    x = as_number(value)
    if x is None or not math.isfinite(x):
        return True
    wa, wb = width(a, value), width(b, value)
    return abs(wa - wb) <= _SAME * max(wa, wb)


def _fail(source: str, where: str, message: str):
    raise ClaimsError(f"{source}: {where}: {message}")


def _check_tolerance(tol: Any, source: str, where: str) -> dict:
    if not isinstance(tol, dict) or not tol or set(tol) - {"rel", "abs"}:
        _fail(source, where, "tolerance must be {rel = x} and/or {abs = x}")
    out = {}
    for k in sorted(tol):
        v = tol[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            _fail(source, where, f"tolerance {k} must be a finite number >= 0, not {v!r}")
        out[k] = float(v)
    return out


def _check_scale(scale: Any, source: str, where: str) -> float:
    if (isinstance(scale, bool) or not isinstance(scale, (int, float))
            or not math.isfinite(scale) or scale <= 0):
        _fail(source, where, f"scale must be a finite number > 0, not {scale!r}")
    return float(scale)


def _check_kind(kind: Any, source: str, where: str) -> str:
    if kind not in KINDS:
        _fail(source, where, f"kind must be one of {', '.join(KINDS)}, not {kind!r}")
    return kind


def _check_basis(basis: Any, source: str, where: str) -> str:
    if basis not in BASES:
        _fail(source, where, f"basis must be one of {', '.join(BASES)}, not {basis!r}")
    return basis


def _check_quantity(quantity: Any, source: str, where: str) -> str | None:
    if quantity is not None and quantity not in QUANTITIES:
        _fail(source, where, f"quantity must be one of {', '.join(QUANTITIES)}, not {quantity!r}")
    return quantity


def _string(c: dict, key: str, source: str, where: str) -> str:
    v = c.get(key, "")
    if not isinstance(v, str):
        _fail(source, where, f"{key} must be a string")
    return v.strip()


def check_settings(settings: Any, source: str, where: str) -> dict:
    """Validate ``{name: {value, reason}}`` (a non-empty one-line reason for every setting)."""
    if not isinstance(settings, dict):
        _fail(source, where, "settings must be a table {name = {value = ..., reason = ...}}")
    for name, s in settings.items():
        if not isinstance(s, dict) or set(s) != {"value", "reason"}:
            _fail(source, where, f"setting {name!r} must be {{value = ..., reason = ...}}")
        if not isinstance(s["reason"], str) or not s["reason"].strip():
            _fail(source, where, f"setting {name!r} needs a one-line reason")
    return settings


def parse_claims(data: dict, source: str, chapter: str = "") -> list[Claim]:
    """Validate the parsed TOML of one claims file."""
    unknown = set(data) - {"defaults", "claim"}
    if unknown:
        _fail(source, "top level", f"unknown table(s) {', '.join(sorted(unknown))}")
    defaults = data.get("defaults", {})
    if not isinstance(defaults, dict) or set(defaults) - DEFAULT_KEYS:
        _fail(source, "[defaults]", f"only {', '.join(sorted(DEFAULT_KEYS))} may have defaults")
    d_tol = _check_tolerance(defaults["tolerance"], source, "[defaults]") \
        if "tolerance" in defaults else None
    d_scale = _check_scale(defaults.get("scale", 1.0), source, "[defaults]")
    d_kind = _check_kind(defaults.get("kind", "computed"), source, "[defaults]")
    d_basis = _check_basis(defaults.get("basis", "computed"), source, "[defaults]")
    d_quantity = _check_quantity(defaults.get("quantity"), source, "[defaults]")
    raw = data.get("claim", [])
    if not isinstance(raw, list):
        _fail(source, "top level", "claims must be an array of tables [[claim]]")
    claims: list[Claim] = []
    seen: set[str] = set()
    for i, c in enumerate(raw, start=1):
        where = f"claim #{i}"
        if not isinstance(c, dict):
            _fail(source, where, "must be a table")
        cid = c.get("id")
        if not isinstance(cid, str) or not cid.strip():
            _fail(source, where, "needs a non-empty string id")
        where = f"claim {cid!r}"
        if cid in seen:
            _fail(source, where, "duplicate id")
        seen.add(cid)
        extra = set(c) - CLAIM_KEYS
        if extra:
            _fail(source, where, f"unknown key(s) {', '.join(sorted(extra))}")
        for key in ("artifact", "printed"):
            if key not in c:
                _fail(source, where, f"missing required key {key!r}")
        if not isinstance(c["artifact"], str) or not c["artifact"].strip():
            _fail(source, where, "artifact must be a non-empty string, e.g. 'Table 3.1'")
        printed = c["printed"]
        if isinstance(printed, bool) or not isinstance(printed, (int, float, str)):
            _fail(source, where, f"printed must be a number or a string, not {printed!r}")
        if isinstance(printed, float) and math.isnan(printed):
            _fail(source, where, "printed must not be nan")
        if isinstance(printed, str) and not printed.strip():
            _fail(source, where, "printed must not be empty")
        scale = _check_scale(c["scale"], source, where) if "scale" in c else d_scale
        kind = _check_kind(c.get("kind", d_kind), source, where)
        quantity = _check_quantity(c.get("quantity", d_quantity), source, where)
        decimals = _check_decimals(c, printed, quantity, source, where)
        reason = _string(c, "tolerance_reason", source, where)
        tol = _claim_tolerance(c, printed, scale, quantity, decimals, reason, d_tol,
                               source, where)
        basis = _check_basis(c.get("basis", d_basis), source, where)
        basis_note = _string(c, "basis_note", source, where)
        if basis in NOTED_BASES and not basis_note:
            _fail(source, where, f"a {basis} claim needs a basis_note (which parameter or input)")
        group = _string(c, "group", source, where)
        if "group" in c and not group:
            _fail(source, where, "group must be a non-empty string")
        diagnosis = c.get("diagnosis", "")
        note = c.get("note", "")
        if not isinstance(diagnosis, str) or not isinstance(note, str):
            _fail(source, where, "diagnosis and note must be strings")
        if kind != "computed" and not diagnosis.strip():
            _fail(source, where, f"a {kind} claim needs a diagnosis (why it cannot be computed)")
        settings = check_settings(c.get("settings", {}), source, where)
        claims.append(Claim(
            id=cid, artifact=c["artifact"].strip(), printed=printed, tolerance=tol, scale=scale,
            kind=kind, diagnosis=diagnosis.strip(), settings=settings, note=note.strip(),
            chapter=chapter, source=source, basis=basis, basis_note=basis_note,
            quantity=quantity, decimals=decimals, tolerance_reason=reason, group=group,
        ))
    return claims


def _check_decimals(c: dict, printed: Any, quantity: str | None, source: str,
                    where: str) -> int | None:
    if "decimals" not in c:
        return None
    d = c["decimals"]
    if isinstance(d, bool) or not isinstance(d, int):
        _fail(source, where, f"decimals must be an integer, not {d!r}")
    if quantity is None:
        _fail(source, where, "decimals (the last printed digit) needs a quantity")
    if quantity == "exact":
        _fail(source, where, "decimals means nothing for an exact quantity")
    shown = printed_decimals(printed)
    if shown is None:
        _fail(source, where, "decimals needs a finite printed number")
    if d < shown:
        _fail(source, where, f"decimals = {d} but the printed number shows {shown}")
    return d


def _claim_tolerance(c: dict, printed: Any, scale: float, quantity: str | None,
                     decimals: int | None, reason: str, d_tol: dict | None, source: str,
                     where: str) -> dict:
    """The claim's tolerance: its own, else the policy's (with a quantity), else the file's
    default.  Its own must equal the policy's unless it gives a ``tolerance_reason``."""
    own = _check_tolerance(c["tolerance"], source, where) if "tolerance" in c else None
    policy = policy_tolerance(quantity, printed, scale, decimals) if quantity else None
    if own is not None and policy is not None:
        value = as_number(printed)
        value = printed if value is None else value * scale
        departs = not same_tolerance(own, policy, value)
        if departs and not reason:
            _fail(source, where, f"tolerance {own} departs from the policy for a {quantity} "
                  f"quantity ({policy}): drop it or give a tolerance_reason")
        if not departs and reason:
            _fail(source, where, "tolerance_reason given but the tolerance is the policy's")
    elif reason and own is None:
        _fail(source, where, "tolerance_reason without a tolerance of the claim's own")
    tol = own if own is not None else policy if policy is not None else d_tol
    if tol is None:
        _fail(source, where, "no tolerance (no quantity and no [defaults] tolerance)")
    return tol


def load_file(path: str | Path, chapter: str | None = None) -> list[Claim]:
    """Load and validate one claims file (``chapter`` defaults to the file stem, ``ch3``)."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ClaimsError(f"{p}: invalid TOML: {exc}") from None
    except OSError as exc:
        raise ClaimsError(f"{p}: cannot read: {exc.strerror}") from None
    return parse_claims(data, str(p), chapter if chapter is not None else p.stem)


def claim_files(claims_dir: str | Path | None = None) -> dict[str, Path]:
    """``{chapter: path}`` of the claims files present (``ch3.toml`` -> ``ch3``).

    Only files named after a chapter (``ch2.toml``, ``ch10.toml``, ``chB.toml``) are claims
    files; anything else there (e.g. a staging file ``_ch3_solar.toml``) is ignored.
    """
    d = Path(claims_dir) if claims_dir is not None else CLAIMS_DIR
    if not d.is_dir():
        return {}
    return {p.stem: p for p in sorted(d.glob("*.toml")) if CHAPTER_FILE.fullmatch(p.stem)}


def load_chapters(chapters: list[str], claims_dir: str | Path | None = None) -> list[Claim]:
    """The claims of ``chapters`` in chapter order, each file in file order.

    A chapter without a claims file has no claims.  Ids must be unique across the chapters.
    """
    files = claim_files(claims_dir)
    out: list[Claim] = []
    where: dict[str, str] = {}
    for ch in chapters:
        if ch not in files:
            continue
        for c in load_file(files[ch], ch):
            if c.id in where:
                raise ClaimsError(f"{c.source}: claim {c.id!r}: id also used in {where[c.id]}")
            where[c.id] = c.source
            out.append(c)
    return out
