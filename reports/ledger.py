"""The ledger: every printed claim beside its regenerated value, with a status (``ledger.json``).

Statuses (``../shared/DESIGN.md``, "Printed claims and the ledger"), decided in this order:

1. ``not-reproducible`` — the claim's ``kind`` is ``hardware`` or ``not-reproducible`` (the claims
   file must then give a diagnosis; a value a study gives anyway, e.g. a simulated counterpart, is
   kept as ``regenerated``).
2. ``differs-undiagnosed`` with ``regenerated: null`` — no study regenerates a computed claim: a
   *missing* claim, a defect listed in the build summary.
3. The study returned ``regenerated = None`` with a note saying why: ``not-reproducible`` if the
   claim carries a diagnosis, else ``differs-undiagnosed``.  Without a note (a NaN also arrives
   as ``None``) it is ``differs-undiagnosed``.
4. The study gave a ``corrected`` value (the printed formula is wrong) but the claim has no
   diagnosis: ``differs-undiagnosed`` (both values are kept).
5. Within tolerance of ``printed * scale``: ``reproduced-downstream`` if the study flagged the
   value ``downstream`` (it only follows from the thesis's own stated intermediate values), else
   ``reproduced``.
6. Outside the tolerance: ``differs-diagnosed`` with a diagnosis, else ``differs-undiagnosed``.

A status other than ``reproduced`` / ``differs-undiagnosed`` always has a non-empty diagnosis; for
``reproduced-downstream`` without one in the claims file the study's note stands in.

Comparison: numbers within ``max(abs, rel * |value|)``; infinities are equal only to the same
infinity (``"inf"`` == ``"inf"``); non-numeric strings compare equal after trimming; anything else
(lists, complex pairs) never matches a printed number.

**Basis** (:data:`reports.claims.BASES`, ``docs/tolerance-policy.md``): every entry records what
an agreement means (``computed``, ``as-printed-formula``, ``fitted``, ``by-construction``,
``input``), from the claims file; a study that declares a basis for a value must agree
(:class:`~reports.claims.ClaimsError` otherwise, like a value without a claim).  The status keeps
its meaning; the summaries count ``reproduced`` only where the basis is ``computed`` and show the
others under their own names (:func:`verdict`).

**Groups**: the claims of one computation share a ``group``
(:attr:`reports.claims.Claim.group_id`: a simulated table row's index set by default, or what the
claims file declares).
``group_status`` is ``reproduced`` only if every computable member is; a ``computed`` claim that
reproduces while its group does not is counted as ``reproduced (group differs)``: agreement by
coincidence is not a reproduction.

The file is deterministic: claims in claims-file order, artifacts in catalogue order, sorted keys,
floats at ``repr`` precision, no timestamps.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from typing import Any

from reports.catalogue import NOT_REGENERABLE, Entry
from reports.claims import BASES, Claim, ClaimsError, as_number
from reports.study import jsonable

SCHEMA = 1

STATUSES = (
    "reproduced",
    "reproduced-downstream",
    "differs-diagnosed",
    "differs-undiagnosed",
    "not-reproducible",
)

#: Artifact statuses: the study contract's (:data:`reports.study.ARTIFACT_STATUSES`) + ``missing``.
MISSING = "missing"

DOWNSTREAM_DIAGNOSIS = "reproduced only from the thesis's own stated intermediate values"

REPRODUCED = ("reproduced", "reproduced-downstream")

#: How a reproduced claim of each non-computed basis is shown in the summaries.
BASIS_LABELS = {
    "as-printed-formula": "as-printed formula",
    "fitted": "fitted",
    "by-construction": "by construction",
    "input": "input echo",
}
GROUP_DIFFERS = "group differs"

#: The verdicts of the summaries, in display order: ``reproduced`` is reproduced by computation.
VERDICTS = (
    "reproduced",
    f"reproduced ({GROUP_DIFFERS})",
    *(f"reproduced ({BASIS_LABELS[b]})" for b in BASES if b != "computed"),
    "reproduced-downstream",
    f"reproduced-downstream ({GROUP_DIFFERS})",
    *(f"reproduced-downstream ({BASIS_LABELS[b]})" for b in BASES if b != "computed"),
    "differs-diagnosed",
    "differs-undiagnosed",
    "not-reproducible",
)


def within(regenerated: Any, claim: Claim) -> bool:
    """Whether ``regenerated`` matches the claim's value ``printed * scale`` within tolerance."""
    target = claim.value
    r = as_number(regenerated)
    t = as_number(target)
    if t is None:  # a non-numeric printed string
        return isinstance(regenerated, str) and regenerated.strip() == str(target).strip()
    if r is None or math.isnan(r) or math.isnan(t):
        return False
    if math.isinf(r) or math.isinf(t):
        return r == t
    tol = max(claim.tolerance.get("abs", 0.0), claim.tolerance.get("rel", 0.0) * abs(t))
    return abs(r - t) <= tol


def _join(*notes: str) -> str:
    return "; ".join(n.strip() for n in notes if n and n.strip())


def assess(claim: Claim, value: dict | None, study: str | None = None,
           declaring: set | None = None) -> dict:
    """The ledger entry of one claim; ``value`` is the study's record (``StudyOutput.values``).

    ``declaring``: the studies that declare a basis for some value; their undeclared values
    count as ``computed`` in the basis check (a study that knows its echoes, fits and printed
    formulas says so for every value)."""
    settings = dict(jsonable((value or {}).get("settings") or {}))
    settings.update(jsonable(claim.settings))
    regenerated = value.get("regenerated") if value else None
    corrected = value.get("corrected") if value else None
    note = _join(value.get("note", "") if value else "", claim.note)
    diagnosis = claim.diagnosis
    if claim.kind != "computed":
        status = "not-reproducible"
    elif value is None:
        status = "differs-undiagnosed"
        note = _join("missing: no study regenerates this claim", note)
    elif regenerated is None:
        study_note = (value.get("note") or "").strip()
        status = "not-reproducible" if diagnosis and study_note else "differs-undiagnosed"
        if not study_note:  # also what a NaN becomes: never mistaken for a reasoned "no value"
            note = _join(note, "the study gives no value (None or NaN) and no note saying why")
        elif not diagnosis:
            note = _join(note, "the study gives no value and the claim has no diagnosis")
    elif corrected is not None and not diagnosis:
        status = "differs-undiagnosed"
        note = _join(note, "the study gives a corrected value: the claim needs a diagnosis")
    elif within(regenerated, claim):
        if value.get("downstream"):
            status = "reproduced-downstream"
            diagnosis = diagnosis or value.get("note", "").strip() or DOWNSTREAM_DIAGNOSIS
        else:
            status = "reproduced"
    else:
        status = "differs-diagnosed" if diagnosis else "differs-undiagnosed"
    declared = (value or {}).get("basis")
    if declared is None and study in (declaring or ()):
        declared = "computed"  # a study that declares bases answers for all of its values
    if declared is not None and declared != claim.basis:
        raise ClaimsError(f"{claim.source}: claim {claim.id!r}: basis {claim.basis!r} in the "
                          f"claims file, but study {study} declares {declared!r}")
    basis_note = claim.basis_note or ((value or {}).get("basis_note") or "").strip()
    return {
        "id": claim.id,
        "artifact": claim.artifact,
        "printed": claim.printed,
        "scale": claim.scale,
        "regenerated": regenerated,
        "corrected": corrected,
        "status": status,
        "basis": claim.basis,
        "basis_note": basis_note,
        "quantity": claim.quantity,
        "diagnosis": diagnosis,
        "settings": settings,
        "tolerance": dict(claim.tolerance),
        "tolerance_reason": claim.tolerance_reason,
        "group": claim.group_id,
        "group_status": status,  # set for the whole group by claim_entries
        "study": study if value is not None else None,
        "note": note,
    }


def group_status(statuses: list[str]) -> str:
    """The verdict of one computation from its computable members' statuses: ``reproduced``
    only if every one is, ``reproduced-downstream`` if every one is reproduced one way or the
    other, else the worst of them (``differs-undiagnosed``, ``differs-diagnosed``,
    ``not-reproducible``); ``not-reproducible`` when no member is computable."""
    if not statuses:
        return "not-reproducible"
    if all(s == "reproduced" for s in statuses):
        return "reproduced"
    if all(s in REPRODUCED for s in statuses):
        return "reproduced-downstream"
    for worst in ("differs-undiagnosed", "differs-diagnosed", "not-reproducible"):
        if worst in statuses:
            return worst
    raise AssertionError(statuses)  # pragma: no cover


def set_groups(entries: list[dict], claims: list[Claim]) -> None:
    """Give every entry its group's verdict (``group_status``) over the group's computable
    members."""
    computable = {c.id for c in claims if c.computable}
    members: dict[str, list[str]] = {}
    for e in entries:
        if e["id"] in computable:
            members.setdefault(e["group"], []).append(e["status"])
    for e in entries:
        e["group_status"] = group_status(members.get(e["group"], []))


def verdict(entry: dict) -> str:
    """The summary label of a ledger entry: the status, qualified for a reproduced claim whose
    basis is not ``computed`` (``reproduced (input echo)``) or whose group is not reproduced
    (``reproduced (group differs)``).  Plain ``reproduced`` is reproduced by computation."""
    status = entry.get("status", "")
    if status not in REPRODUCED:
        return status
    basis = entry.get("basis", "computed")
    if basis != "computed":
        return f"{status} ({BASIS_LABELS.get(basis, basis)})"
    if entry.get("group_status", status) not in REPRODUCED:
        return f"{status} ({GROUP_DIFFERS})"
    return status


def check_unclaimed(values: dict[str, tuple[str, dict]], claims: list[Claim]) -> None:
    """A study value with no claim is an error (a typo guard): raise :class:`ClaimsError`."""
    known = {c.id for c in claims}
    extra = [(cid, study) for cid, (study, _) in values.items() if cid not in known]
    if extra:
        listed = ", ".join(f"{cid!r} (study {study})" for cid, study in extra[:5])
        more = f" and {len(extra) - 5} more" if len(extra) > 5 else ""
        raise ClaimsError(f"study values without a claim in the claims files: {listed}{more} "
                          f"(fix the id, or add the claim to reports/claims/<chapter>.toml)")


def claim_entries(claims: list[Claim], values: dict[str, tuple[str, dict]]) -> list[dict]:
    """Assess every claim (claims-file order); ``values`` maps claim id -> (study key, record)."""
    check_unclaimed(values, claims)
    declaring = {study for study, rec in values.values() if rec.get("basis") is not None}
    out = []
    for c in claims:
        study, value = values.get(c.id, (None, None))
        out.append(assess(c, value, study, declaring))
    set_groups(out, claims)
    return out


def artifact_entries(
    entries: list[Entry],
    declared: dict[str, dict],
    files: dict[str, list[str]],
) -> list[dict]:
    """One entry per catalogue table/figure of the built chapters (catalogue order).

    ``declared``: artifact id -> ``{"status", "reason"}`` from the studies; ``files``: artifact id
    -> report-relative files written for it.  Undeclared diagrams and photographs are
    ``not-regenerable``; anything else undeclared is ``missing``.
    """
    out = []
    for e in entries:
        written = sorted(files.get(e.id, []))
        if e.id in declared:
            status, reason = declared[e.id]["status"], declared[e.id].get("reason", "")
        elif e.cls in NOT_REGENERABLE:
            status, reason = "not-regenerable", NOT_REGENERABLE[e.cls]
        else:
            status = MISSING
            reason = ("rendered by a study that declares no status for it" if written
                      else "no study regenerates it")
        out.append({"id": e.id, "kind": e.kind.lower(), "class": e.cls, "status": status,
                    "files": written, "reason": reason})
    return out


def document(claims: list[dict], artifacts: list[dict], provenance: dict) -> dict:
    return {"schema": SCHEMA, "claims": claims, "artifacts": artifacts, "provenance": provenance}


def dumps(doc: dict) -> str:
    """The canonical text of ``ledger.json``."""
    return json.dumps(doc, sort_keys=True, indent=1, allow_nan=False, ensure_ascii=False) + "\n"


def _ordered(counter: Counter, order) -> dict:
    known = {k: counter[k] for k in order if counter.get(k)}
    return known | dict(sorted((k, v) for k, v in counter.items() if k not in known))


def summary(doc: dict) -> dict:
    """Counts by status, by verdict (reproduced by computation apart from the other bases and
    from reproduced claims whose group differs) and by basis, and the visible defects (missing
    claims and artifacts).

    ``claims``: counts by ``status`` (all bases); ``verdicts``: counts by :func:`verdict`;
    ``reproduced_by_computation``: the plain ``reproduced`` verdicts; ``bases``: {basis:
    {status: n}}; ``group_differs``: ids of claims that reproduce while their group does not.
    """
    claims = doc.get("claims", [])
    artifacts = doc.get("artifacts", [])
    missing = [c["id"] for c in claims if c.get("study") is None
               and c.get("status") == "differs-undiagnosed" and c.get("regenerated") is None]
    missing_set = set(missing)
    verdicts = Counter(verdict(c) for c in claims)
    bases: dict[str, Counter] = {}
    for c in claims:
        bases.setdefault(c.get("basis", "computed"), Counter())[c["status"]] += 1
    return {
        "claims": dict(sorted(Counter(c["status"] for c in claims).items())),
        "verdicts": _ordered(verdicts, VERDICTS),
        "reproduced_by_computation": verdicts.get("reproduced", 0),
        "bases": {b: _ordered(bases[b], STATUSES) for b in [*BASES, *sorted(bases)]
                  if b in bases},
        "group_differs": [c["id"] for c in claims if verdict(c).endswith(f"({GROUP_DIFFERS})")],
        "artifacts": dict(sorted(Counter(a["status"] for a in artifacts).items())),
        "n_claims": len(claims),
        "n_artifacts": len(artifacts),
        "missing_claims": missing,
        "missing_artifacts": [a["id"] for a in artifacts if a["status"] == MISSING],
        "undiagnosed": [c["id"] for c in claims if c["status"] == "differs-undiagnosed"
                        and c["id"] not in missing_set],
    }
