"""The study kit: the pieces every chapter study shares, so a study reads like its section.

- :class:`~reports.study.Settings` (re-exported): ``s.horizon`` is a recorded setting's value,
  ``s.pick("horizon")`` the records a claim used.
- Figures: :func:`series` (one line of a panel, decimated by :func:`reports.study.decimate`) and
  :func:`panel` (one axes of a figure), the shapes :meth:`StudyOutput.figure` documents.
- Indices: :func:`indices` is the one divergence rule of the studies: the ISE, IAE, ITSE, ITAE
  (2.32) of an error, or ``None`` when the response is non-finite or beyond a bound.  The bound
  is a recorded setting of the study that uses one (``divergence_bound``, made by
  :func:`divergence_bound` with its reason), never a constant no setting records.
- Claim ids typed once: :meth:`StudyOutput.value` returns the table cell ``{"claim": id}`` of
  the value it records; :class:`Claims` builds the ids of one table from a prefix and parts (the
  recording loop and the table rows name the parts, the id format is written once); :func:`claim`
  is the cell of an id built by a study's own id function.

Written here (no library has them): the figure-dict shapes are this project's contract.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from numeric.indices import performance_indices
from reports.study import Settings, StudyOutput, decimate, setting

__all__ = ["Settings", "series", "panel", "INDICES", "diverged", "indices", "divergence_bound",
           "regulation_indices", "claim", "Claims"]

#: The four integral indices (2.32) the thesis tabulates.
INDICES = ("ISE", "IAE", "ITSE", "ITAE")


# --- figures ---------------------------------------------------------------------------------

def series(x, y, label: str | None, style: str | None = "-", *, n: int = 1500,
           **extra: Any) -> dict:
    """One line of a panel: ``(x, y)`` decimated to at most ``n`` points (:func:`decimate`
    keeps each bucket's first sample and extremes), with its label (``None``: not in the
    legend) and style (``None``: no ``style`` key, the renderer's default); ``extra`` (e.g.
    ``color``, ``fill``, ``alpha``) is passed through."""
    xs, ys = decimate(x, y, n)
    out = {"label": label, "x": xs, "y": ys}
    if style is not None:
        out["style"] = style
    return {**out, **extra}


def panel(title: str, xlabel: str, ylabel: str, lines: Iterable[dict], **opts: Any) -> dict:
    """One axes of a figure: title, axis labels and its series; ``opts`` are the optional keys
    of :meth:`StudyOutput.figure` (``xlim``, ``ylim``, ``xscale``, ``yscale``) and appear only
    when given."""
    return {"title": title, "xlabel": xlabel, "ylabel": ylabel, "series": list(lines), **opts}


# --- indices and the divergence rule --------------------------------------------------------

def divergence_bound(value: float | None, reason: str) -> dict:
    """The recorded setting ``divergence_bound``: a response is *diverged* (its indices are
    unbounded) when non-finite or when ``max |response| > value`` (``None``: non-finite only)."""
    return setting(value, reason)


def diverged(y, bound: float | None = None) -> bool:
    """Whether the response ``y`` (any shape) has a non-finite sample or ``max |y| > bound``."""
    y = np.asarray(y, dtype=float)
    if not np.all(np.isfinite(y)):
        return True
    return bound is not None and y.size > 0 and float(np.max(np.abs(y))) > bound


def _of(t, e, names) -> dict:
    d = performance_indices(t, e)
    return {k: float(d[k]) for k in names}


def indices(t, e, *, bound: float | None = None, of=None,
            names: tuple[str, ...] = INDICES) -> dict | None:
    """The indices ``names`` (2.32) of the error ``e`` sampled on ``t``, or ``None`` when the
    response diverged (:func:`diverged` of ``of``, by default the errors themselves, with
    ``bound``: the study's recorded ``divergence_bound``).

    ``e``: one error (1-D) -> ``{name: float}``; a mapping ``{signal: error}`` ->
    ``{signal: {name: float}}`` (``None`` when any of them diverged).  ``of``: the response the
    rule looks at when it is not the error (e.g. every output of a multi-output run)."""
    if of is None:
        of = list(e.values()) if isinstance(e, Mapping) else e
    if diverged(of, bound):
        return None
    if isinstance(e, Mapping):
        return {sig: _of(t, x, names) for sig, x in e.items()}
    return _of(t, e, names)


def regulation_indices(t, y, signals: tuple[str, ...], *, bound: float | None = None,
                       names: tuple[str, ...] = INDICES) -> dict | None:
    """The indices of the regulation errors ``-y[j]`` of the outputs ``signals`` of one run
    (``y``: ``[len(signals), nt]``): ``{signal: {name: float}}``, or ``None`` when any output
    diverged (:func:`indices` with ``of=y``)."""
    return indices(t, {sig: -y[j] for j, sig in enumerate(signals)}, bound=bound, of=y,
                   names=names)


# --- claim ids -------------------------------------------------------------------------------

def claim(claim_id: str) -> dict:
    """The table cell that shows a claim (printed | regenerated | status)."""
    return {"claim": claim_id}


class Claims:
    """Record values under ids built once: ``c = Claims(out, "T3.8")``;
    ``c.value("position/proposed/ISE", v, settings=...)`` records ``T3.8/position/proposed/ISE``
    and returns its table cell ``{"claim": id}``; ``c.id(...)`` is the id alone."""

    def __init__(self, out: StudyOutput, prefix: str = ""):
        self.out = out
        self.prefix = prefix

    def id(self, *parts: Any) -> str:
        return "/".join(str(p) for p in ((self.prefix,) if self.prefix else ()) + parts)

    def cell(self, *parts: Any) -> dict:
        return claim(self.id(*parts))

    def value(self, key: str | tuple, regenerated: Any, **kw: Any) -> dict:
        parts = key if isinstance(key, tuple) else (key,)
        cid = self.id(*parts)
        self.out.value(cid, regenerated, **kw)
        return claim(cid)
