"""The study contract: what a chapter study returns and how it is registered.

A *study* is a pure function ``f(settings: dict) -> StudyOutput``.  It regenerates the values of
printed claims (keyed by claim id), tables (cells that point at claim ids) and figures (plain line
data, rendered to SVG by :mod:`reports.figures`).  Studies never read the claims files: the
ledger (:mod:`reports.ledger`) puts the printed numbers beside the regenerated ones.

Settings are ``{name: {"value": ..., "reason": "one line"}}``: everything the regeneration needs
that the thesis does not state, or states wrongly.  They are part of the cache key and are copied
into the ledger for every claim the study produces.

A registered study receives its settings as a :class:`Settings` (``s.horizon`` or
``s["horizon"]`` is the value; ``s.pick("horizon")`` the records a claim used, for the ledger),
whether the caller passes a ``Settings`` or the plain dict of records.  Registration::

    SETTINGS = {"horizon": setting(20.0, "the horizon is not printed; responses settle by 10 s")}

    @study("ch3", "examples", title="3.3 Illustrative examples", settings=SETTINGS)
    def illustrative_examples(s: Settings):
        out = StudyOutput()
        out.value("T3.1/ex1/proposed/ref/ISE", ise(s.horizon), settings=s.pick("horizon"))
        ...
        return out

The shared helpers of the studies (figure series and panels, the divergence rule of the
indices, claim-id tables) are in :mod:`reports.kit`.
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from reports.claims import BASES

REGISTRY: dict[str, list[StudySpec]] = {}

ARTIFACT_STATUSES = (
    "regenerated",
    "simulated-counterpart",
    "rendered-input",
    "rule-table",
    "not-regenerable",
)


def setting(value: Any, reason: str) -> dict:
    """One recorded setting with its one-line reason."""
    return {"value": value, "reason": reason}


class Settings(Mapping):
    """The recorded settings of a study, read by name: ``s.horizon`` / ``s["horizon"]`` is the
    value of the record ``{"value": ..., "reason": ...}``; ``s.pick(*names)`` the records a claim
    used (:meth:`StudyOutput.value`'s ``settings``: the ledger copies them).  As a mapping it is
    name -> value (``dict(s)``).  The records are not copied: the recorded settings stay the
    dict the study registered (the cache key and the ledger depend on it)."""

    __slots__ = ("_records",)

    def __init__(self, records: Mapping[str, dict]):
        for name, rec in records.items():
            if not isinstance(rec, Mapping) or "value" not in rec:
                raise ValueError(f"setting {name!r} is not a record {{'value', 'reason'}}")
            if hasattr(Settings, name):
                raise ValueError(f"setting {name!r} shadows Settings.{name}")
        object.__setattr__(self, "_records", records)

    @classmethod
    def of(cls, settings: Settings | Mapping[str, dict]) -> Settings:
        """``settings`` itself when it is a :class:`Settings`, else its records wrapped."""
        return settings if isinstance(settings, Settings) else cls(settings)

    def __getitem__(self, name: str) -> Any:
        return self._records[name]["value"]

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self._records[name]["value"]
        except KeyError:
            raise AttributeError(f"no setting {name!r}") from None

    def __setattr__(self, name, value):
        raise AttributeError("Settings are read-only (change the records before the run)")

    def __iter__(self) -> Iterator[str]:
        return iter(self._records)

    def __len__(self) -> int:
        return len(self._records)

    def __repr__(self) -> str:
        return f"Settings({dict(self)!r})"

    def __reduce__(self):
        return (Settings, (self._records,))

    @property
    def records(self) -> Mapping[str, dict]:
        """All records ``{name: {"value", "reason"}}`` (as registered)."""
        return self._records

    def key(self) -> str:
        """The records as JSON text with sorted keys: a hashable cache key of the settings
        (:meth:`from_key` reads it back)."""
        return json.dumps(self._records, sort_keys=True)

    @classmethod
    def from_key(cls, key: str) -> Settings:
        """The :class:`Settings` of a :meth:`key`."""
        return cls(json.loads(key))

    def pick(self, *names: str) -> dict:
        """The records of ``names``, in that order: the settings a claim used."""
        return {n: self._records[n] for n in names}


def jsonable(x: Any) -> Any:
    """Convert numpy scalars/arrays, complex numbers and non-finite floats to JSON values.

    ``inf`` becomes the string ``"inf"`` (``"-inf"``), ``nan`` becomes ``None``; floats are kept
    at full precision (the ledger rounds nothing).
    """
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if hasattr(x, "tolist") and not isinstance(x, (str, bytes)):
        return jsonable(x.tolist())
    if isinstance(x, bool) or x is None or isinstance(x, str):
        return x
    if isinstance(x, int):
        return int(x)
    if isinstance(x, complex):
        return [jsonable(x.real), jsonable(x.imag)]
    try:
        f = float(x)
    except (TypeError, ValueError):
        return str(x)
    if math.isnan(f):
        return None
    if math.isinf(f):
        return "inf" if f > 0 else "-inf"
    return f


@dataclass
class StudyOutput:
    """Everything one study regenerates.

    ``values``: claim id -> {"regenerated", "corrected", "settings", "downstream", "note",
    "basis", "basis_note"}.
    ``tables``: {"id", "title", "columns", "rows", "notes"}; a cell is a label string, a
    number, or ``{"claim": id}`` (the renderer shows printed | regenerated | status for it), or
    ``{"value": x}`` for a regenerated number with no printed counterpart.
    ``figures``: {"id", "title", "panels": [{"title", "xlabel", "ylabel", "series":
    [{"label", "x", "y", "style"}], "xlim", "ylim", "xscale", "yscale"}], "layout": [rows, cols],
    "note"}.
    ``artifacts``: {"id": "Table 3.1", "status": one of ARTIFACT_STATUSES, "reason": str}.
    ``sections``: {"title", "blocks"}: structured text (:mod:`reports.content`), never HTML; a
    table cell may also be a formula, :func:`reports.content.math`.
    """

    values: dict[str, dict] = field(default_factory=dict)
    tables: list[dict] = field(default_factory=list)
    figures: list[dict] = field(default_factory=list)
    artifacts: list[dict] = field(default_factory=list)
    sections: list[dict] = field(default_factory=list)

    def value(
        self,
        claim_id: str,
        regenerated: Any,
        *,
        corrected: Any = None,
        settings: dict | None = None,
        downstream: bool = False,
        note: str = "",
        basis: str | None = None,
        basis_note: str = "",
    ) -> dict:
        """Record the regenerated (and, where the printed formula is wrong, corrected) value;
        return the table cell that shows it, ``{"claim": claim_id}`` (the id typed once).

        ``basis`` (optional): what the study knows an agreement would mean, one of
        :data:`reports.claims.BASES` (``input`` for an echo of the data the computation uses,
        ``as-printed-formula``, ``fitted``, ``by-construction``); the claims file must declare
        the same (the ledger checks it).  ``basis_note``: which parameter or input.
        """
        if claim_id in self.values:
            raise ValueError(f"claim {claim_id} regenerated twice")
        if basis is not None and basis not in BASES:
            raise ValueError(f"claim {claim_id}: unknown basis {basis!r}")
        self.values[claim_id] = {
            "regenerated": jsonable(regenerated),
            "corrected": jsonable(corrected),
            "settings": jsonable(settings or {}),
            "downstream": bool(downstream),
            "note": note,
            "basis": basis,
            "basis_note": basis_note,
        }
        return {"claim": claim_id}

    def table(self, table_id: str, title: str, columns: list[str], rows: list[list],
              notes: str = ""):
        self.tables.append(
            {"id": table_id, "title": title, "columns": list(columns),
             "rows": jsonable(rows), "notes": notes}
        )

    def figure(self, figure_id: str, title: str, panels: list[dict], layout=None, note: str = ""):
        if layout is None:
            layout = [1, len(panels)] if len(panels) <= 3 else [2, math.ceil(len(panels) / 2)]
        self.figures.append(
            {"id": figure_id, "title": title, "panels": jsonable(panels),
             "layout": list(layout), "note": note}
        )

    def artifact(self, artifact_id: str, status: str, reason: str = "") -> None:
        if status not in ARTIFACT_STATUSES:
            raise ValueError(f"unknown artifact status {status!r}")
        self.artifacts.append({"id": artifact_id, "status": status, "reason": reason})

    def section(self, title: str, *blocks: Any) -> None:
        """Free text for the chapter page: blocks of :mod:`reports.content` (paragraphs, lists,
        formulas, small tables; a plain string is a paragraph).  No HTML: the report renders
        the blocks with its templates and escapes every string."""
        from reports import content

        self.sections.append({"title": title, "blocks": [
            content.p(b) if isinstance(b, str) else b for b in blocks]})

    def to_dict(self) -> dict:
        return {
            "values": self.values,
            "tables": self.tables,
            "figures": self.figures,
            "artifacts": self.artifacts,
            "sections": self.sections,
        }


@dataclass
class StudySpec:
    chapter: str
    name: str
    title: str
    func: Callable[[dict], StudyOutput]
    settings: dict
    module: str

    @property
    def key(self) -> str:
        return f"{self.chapter}/{self.name}"


def study(chapter: str, name: str, *, title: str, settings: dict | None = None):
    """Register a pure study function for ``chapter`` (``ch2``, ``ch3``, ...).

    The registered (and returned) function takes the settings as a :class:`Settings` or as
    the plain dict of records and calls ``func`` with a :class:`Settings`."""

    def deco(func):
        @functools.wraps(func)
        def run(s: Settings | Mapping[str, dict]) -> StudyOutput:
            return func(Settings.of(s))

        spec = StudySpec(chapter, name, title, run, dict(settings or {}), func.__module__)
        specs = REGISTRY.setdefault(chapter, [])
        if any(s.name == name for s in specs):
            raise ValueError(f"study {chapter}/{name} registered twice")
        specs.append(spec)
        run.spec = spec
        return run

    return deco


def decimate(x, y, n: int = 1500) -> tuple[list, list]:
    """At most ``n`` points of a series ``(x, y)`` for a figure: per bucket the first sample
    and the extremes, so short spikes (saturation, kicks) survive that a plain stride drops."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if x.size <= n:
        return x.tolist(), y.tolist()
    nb = max(1, (n - 1) // 3)
    edges = np.linspace(0, x.size - 1, nb + 1).astype(int)
    keep = {0, x.size - 1}
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        seg = y[lo:hi + 1]
        keep.update((lo, lo + int(np.argmin(seg)), lo + int(np.argmax(seg))))
    idx = np.array(sorted(keep))
    return x[idx].tolist(), y[idx].tolist()
