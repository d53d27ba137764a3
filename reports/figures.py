"""Figure dicts (:class:`reports.study.StudyOutput` ``figures``) -> deterministic SVG text.

A figure is ``{"id", "title", "panels", "layout": [rows, cols], "note"}`` (plus, after
:func:`annotate`, ``status``, ``simulated`` and ``caption``); a panel is ``{"title", "xlabel",
"ylabel", "series", "xlim", "ylim", "xscale", "yscale", "legend", "grid"}``; a series is
``{"label", "x", "y", "style", "color", "fill", "y2", "alpha"}``:

- ``style``: a matplotlib format string — ``"-"`` (default), ``"--"``, ``":"``, ``"-."``,
  ``"o"`` (markers only), ``"o-"``, ...;
- ``fill: true`` (or ``style: "fill"``): the closed polygon ``(x, y)`` filled (regions, e.g. the
  stable region of a stability boundary locus);
- ``y2``: the band between ``y`` and ``y2`` filled;
- values may be ``None`` (gaps) or ``"inf"``/``"-inf"`` (as :func:`reports.study.jsonable` writes
  them);
- ``legend: false`` on a panel: no legend entries from it.

**Simulated counterparts.**  A study declares a figure that stands in for a hardware experiment
with ``out.artifact(id, "simulated-counterpart", ...)``; :func:`annotate` (called by the pipeline
on every study result) marks the figure record ``simulated: true`` when it is so declared *or*
the thesis catalogue (:mod:`reports.catalogue`) classes the figure id ``hardware-measurement``
(a simulation is never passed off as a measurement, even by a study that forgot to say so).
The SVG then carries its own banner, ``"<id>: SIMULATION, not a hardware measurement"``, so the
file says so when opened alone.

**Legends are placed clear of the data** (:func:`_place_legends`), never over a curve:

1. when several panels carry legends that share a label and every label has one look (colour,
   line style, marker) and every look one label across the figure, one legend for the whole
   figure goes below all panels (``loc="outside lower center"``, as many columns as fit);
2. otherwise each panel's legend goes to the first inside corner/edge (:data:`INSIDE`) where its
   frame, grown by :data:`CLEARANCE`, meets no plotted line segment, marker or region outline (in
   display coordinates, checked with :meth:`matplotlib.path.Path.intersects_bbox`);
3. where no inside place is clear, the legend goes outside, right of its panel, and the figure
   is widened by that legend so the panels keep their size.

Moving a legend outside changes the layout, so the placement is repeated until it is stable.

**Size.**  ``path.simplify`` (matplotlib's own, threshold 1/9 pt) merges line segments that
deviate less than 1/9 pt from a straight run (flat, settled parts of responses), and path and
marker coordinates are written to 0.01 pt (:func:`_round_coordinates`; matplotlib writes six
decimals).  Both change nothing a reader can see: one SVG unit is 1 pt = 1/72 in.  Studies already
hand at most ~1,500 min/max-preserving samples per series (:func:`reports.study.decimate`), about
the number of pixel columns of a panel, so no further decimation is done here.  Nothing is
rasterised.

**Speed.**  A figure costs its draws (matplotlib text and tick layout, the constrained layout:
over 80 % of the time; the line data is not what costs, so nothing is decimated further): a panel
legend is placed on a laid-out draw, so :func:`render_svg` then writes the SVG with one more
draw (the SVG canvas's ``print_svg``) instead of ``savefig``'s two (a draw only to run the
layout engine, then the real one) -- the same bytes, a quarter less time.  The pipeline renders
the figures of a build in its worker processes (``reports.pipeline.FigureSet``).

Byte-stable output: a bare :class:`~matplotlib.figure.Figure` (no pyplot state) saved by
matplotlib's SVG writer, the default style, a fixed ``svg.hashsalt`` (element ids),
``svg.fonttype = "none"`` (text stays text: no embedded glyph outlines, smaller files, selectable
labels) and metadata without a date.  Two runs (and two processes) give identical bytes;
``tests/test_figures.py`` checks it.
"""

from __future__ import annotations

import contextlib
import functools
import io
import math
import re
import textwrap

import matplotlib

matplotlib.use("Agg")

import matplotlib.style  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.backends.backend_svg import FigureCanvasSVG  # noqa: E402
from matplotlib.colors import to_hex  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.path import Path  # noqa: E402

from reports import catalogue  # noqa: E402

HASHSALT = "pidkit"
METADATA = {"Date": None, "Creator": "pidkit report (matplotlib)"}
RC = {
    "svg.hashsalt": HASHSALT,
    "svg.fonttype": "none",
    "svg.id": None,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "legend.fontsize": "small",
    "path.simplify": True,
    "path.simplify_threshold": 1 / 9,
}
SCALES = ("linear", "log", "symlog", "logit")
#: SVG user units are points; figures are laid out at this resolution so that display
#: coordinates (the legend placement) are the SVG's own.
DPI = 72
#: Inside places tried for a panel legend, in this order (matplotlib location names).
INSIDE = ("upper right", "upper left", "lower right", "lower left",
          "center right", "center left", "upper center", "lower center")
#: Free space (pt) kept between a legend frame and any plotted line, marker or region outline.
CLEARANCE = 4.0
#: Decimals of the coordinates written (pt): 0.01 pt = 1/7200 in.
DECIMALS = 2

#: The artifact status of a hardware experiment re-run in simulation (reports.study).
SIMULATED_STATUS = "simulated-counterpart"
#: What a simulated counterpart says about itself (SVG banner and the figure record's caption).
SIMULATION_CAPTION = "SIMULATION, not a hardware measurement"
SIMULATION_COLOR = "#b00020"


class FigureError(ValueError):
    """A malformed figure dict (a study bug); the message names the figure, panel and series."""


@functools.cache
def hardware_figures() -> frozenset[str]:
    """The ids of the thesis's figures that are hardware measurements (the catalogue)."""
    return frozenset(e.id for e in catalogue.load()
                     if e.kind == "Figure" and e.cls == "hardware-measurement")


def annotate(output: dict | None) -> None:
    """Add to each figure record of a study result (in place) what the pages show beside it.

    ``status``: the artifact status the study declared for the figure id (``""`` if none);
    ``simulated``: the figure is a hardware experiment re-run in simulation (declared
    ``simulated-counterpart``, or a ``hardware-measurement`` in the catalogue); :func:`render_svg`
    then draws the banner; ``caption``: the one line of plain text the SVG itself shows about its
    status (:data:`SIMULATION_CAPTION` for a simulated counterpart, else ``""``).
    """
    if not output:
        return
    status = {a.get("id"): a.get("status", "") for a in output.get("artifacts", [])}
    for fig in output.get("figures", []):
        st = status.get(fig.get("id"), "")
        fig["status"] = st
        fig["simulated"] = st == SIMULATED_STATUS or fig.get("id") in hardware_figures()
        fig["caption"] = SIMULATION_CAPTION if fig["simulated"] else ""


def _floats(values, where: str) -> list[float]:
    if values is None:
        raise FigureError(f"{where}: missing data")
    out = []
    for v in values:
        if v is None:
            out.append(math.nan)
        elif isinstance(v, str) and v.strip().lower() in ("inf", "+inf", "-inf"):
            out.append(float(v.strip().lower()))
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            out.append(float(v))
        else:
            raise FigureError(f"{where}: not a number: {v!r}")
    return out


def _draw_series(ax, s: dict, where: str) -> None:
    x = _floats(s.get("x"), f"{where} x")
    y = _floats(s.get("y"), f"{where} y")
    if len(x) != len(y):
        raise FigureError(f"{where}: x has {len(x)} values, y has {len(y)}")
    label = s.get("label") or None
    style = s.get("style") or "-"
    kw = {}
    if s.get("color"):
        kw["color"] = s["color"]
    if s.get("y2") is not None:
        y2 = _floats(s["y2"], f"{where} y2")
        if len(y2) != len(x):
            raise FigureError(f"{where}: y2 has {len(y2)} values, x has {len(x)}")
        ax.fill_between(x, y, y2, alpha=s.get("alpha", 0.25), label=label, linewidth=0, **kw)
        return
    if s.get("fill") or style == "fill":
        ax.fill(x, y, alpha=s.get("alpha", 0.25), label=label, **kw)
        return
    try:
        ax.plot(x, y, style, label=label, **kw)
    except ValueError as exc:
        raise FigureError(f"{where}: bad style {style!r}: {exc}") from None


def _draw_panel(ax, panel: dict, where: str) -> None:
    for j, s in enumerate(panel.get("series") or []):
        _draw_series(ax, s, f"{where} series {j + 1} ({s.get('label', '')!s})")
    for axis in ("x", "y"):
        scale = panel.get(f"{axis}scale") or "linear"
        if scale not in SCALES:
            raise FigureError(f"{where}: {axis}scale must be one of {', '.join(SCALES)}")
        getattr(ax, f"set_{axis}scale")(scale)
        lim = panel.get(f"{axis}lim")
        if lim is not None:
            getattr(ax, f"set_{axis}lim")(*_floats(lim, f"{where} {axis}lim"))
        label = panel.get(f"{axis}label")
        if label:
            getattr(ax, f"set_{axis}label")(label)
    if panel.get("title"):
        ax.set_title(panel["title"], fontsize="medium")
    if panel.get("grid") is False:
        ax.grid(False)


# ---- legends ----------------------------------------------------------------------------------

def _look(handle) -> tuple:
    """What tells a legend entry apart on the page: colour, line style, width, marker."""
    if isinstance(handle, Line2D):
        return ("line", to_hex(handle.get_color(), keep_alpha=True), str(handle.get_linestyle()),
                round(float(handle.get_linewidth()), 3), str(handle.get_marker()),
                round(float(handle.get_markersize()), 3))
    face = np.asarray(handle.get_facecolor(), float).reshape(-1, 4)
    return (type(handle).__name__, to_hex(face[0] if len(face) else (0, 0, 0, 0),
                                          keep_alpha=True))


def _entries(ax) -> tuple[list, list[str]]:
    """The axes' legend handles and labels, each (label, look) once."""
    handles, labels, seen = [], [], set()
    for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
        key = (lab, _look(h))
        if key not in seen:
            seen.add(key)
            handles.append(h)
            labels.append(lab)
    return handles, labels


def _shared(entries: list) -> tuple[list, list[str]] | None:
    """One legend for the figure, when that is unambiguous: >= 2 panels with legends, some label
    in two of them, each label one look and each look one label.  ``None`` otherwise."""
    if len(entries) < 2:
        return None
    look_of, label_of, handles, labels, panels_of = {}, {}, [], [], {}
    for _ax, hs, ls in entries:
        for h, lab in zip(hs, ls, strict=True):
            look = _look(h)
            if look_of.setdefault(lab, look) != look or label_of.setdefault(look, lab) != lab:
                return None
            panels_of[lab] = panels_of.get(lab, 0) + 1
            if panels_of[lab] == 1:
                handles.append(h)
                labels.append(lab)
    return (handles, labels) if max(panels_of.values()) > 1 else None


def _finite_runs(points: np.ndarray) -> list[np.ndarray]:
    """The runs of consecutive finite points (a gap, ``nan``/``inf``, breaks a drawn line)."""
    ok = np.isfinite(points).all(axis=1)
    if ok.all():
        return [points]
    edges = np.flatnonzero(np.diff(np.concatenate(([0], ok.astype(np.int8), [0]))))
    return [points[a:b] for a, b in zip(edges[::2], edges[1::2], strict=True)]


def _drawn(ax) -> tuple[list[np.ndarray], list[tuple[np.ndarray, float]]]:
    """What the axes draw, in display coordinates: polylines (line segments and the outlines
    of filled regions) and marker positions with their radius (pt)."""
    lines, markers = [], []
    for line in ax.get_lines():
        if not line.get_visible():
            continue
        xy = line.get_transform().transform(np.asarray(line.get_xydata(), float))
        if str(line.get_linestyle()) not in ("None", "none", "", " "):
            lines.extend(_finite_runs(xy))
        if str(line.get_marker()) not in ("None", "none", "", " "):
            pts = xy[np.isfinite(xy).all(axis=1)]
            markers.append((pts, float(line.get_markersize()) / 2 * ax.figure.dpi / 72))
    for artist in [*ax.collections, *ax.patches]:
        if not artist.get_visible():
            continue
        trans = artist.get_transform()
        paths = artist.get_paths() if hasattr(artist, "get_paths") else [artist.get_path()]
        for path in paths:
            for poly in path.to_polygons(trans, closed_only=False):
                lines.extend(_finite_runs(np.asarray(poly, float)))
    return lines, markers


def _clear(ax, legend) -> bool:
    """Whether the legend frame, grown by CLEARANCE, meets nothing the axes draw."""
    box = legend.get_window_extent().padded(CLEARANCE * ax.figure.dpi / 72)
    lines, markers = _drawn(ax)
    for run in lines:
        if len(run) == 1:
            if box.contains(*run[0]):
                return False
        elif Path(run).intersects_bbox(box, filled=False):
            return False
    for pts, radius in markers:
        if len(pts) and np.any((pts[:, 0] >= box.x0 - radius) & (pts[:, 0] <= box.x1 + radius)
                               & (pts[:, 1] >= box.y0 - radius)
                               & (pts[:, 1] <= box.y1 + radius)):
            return False
    return True


def _inside_legend(ax, handles, labels) -> bool:
    """Put the legend at the first clear inside place; False (no legend left) if none is."""
    for loc in INSIDE:
        legend = ax.legend(handles, labels, loc=loc)
        if _clear(ax, legend):
            return True
    ax.get_legend().remove()
    return False


def _figure_legend(fig, handles, labels) -> None:
    """One legend below all panels, in as many (balanced) columns as fit the figure's width."""
    avail = fig.get_figwidth() * fig.dpi - 2 * CLEARANCE
    n = len(labels)
    for cols in range(n, 0, -1):
        rows = math.ceil(n / cols)
        legend = fig.legend(handles, labels, loc="outside lower center",
                            ncols=math.ceil(n / rows))
        if cols == 1 or legend.get_window_extent().width <= avail:
            return
        legend.remove()


def _panel_legends(fig, grid: np.ndarray, entries: list) -> None:
    """Rules 2 and 3 of the module docstring, repeated until no legend moves.  The layout of
    the last pass's draw is final (legends moved inside a panel since do not change it)."""
    column = {ax: c for (_r, c), ax in np.ndenumerate(grid)}
    base_width = fig.get_figwidth()
    outside: dict = {}
    for _ in range(len(entries) + 1):
        fig.draw_without_rendering()  # the layout the placement is checked against
        moved = False
        for ax, handles, labels in entries:
            if ax in outside:
                continue
            legend = ax.get_legend()
            if legend is not None and _clear(ax, legend):
                continue
            if not _inside_legend(ax, handles, labels):
                outside[ax] = ax.legend(handles, labels, loc="upper left",
                                        bbox_to_anchor=(1.0, 1.0))
                moved = True
        if not moved:
            return
        extra: dict[int, float] = {}
        for ax, legend in outside.items():
            width = legend.get_window_extent().width + 2 * CLEARANCE
            extra[column[ax]] = max(extra.get(column[ax], 0.0), width)
        fig.set_size_inches(base_width + sum(extra.values()) / fig.dpi, fig.get_figheight())


def _place_legends(fig, grid: np.ndarray, panels: list[dict]) -> bool:
    """Legends clear of the data (the rules of the module docstring); True when the figure
    was laid out (drawn) after the last change that can move its layout."""
    entries = []
    for ax, panel in zip(grid.ravel(), panels, strict=False):
        if panel.get("legend", True) is False:
            continue
        handles, labels = _entries(ax)
        if handles:
            entries.append((ax, handles, labels))
    if not entries:
        return False
    shared = _shared(entries)
    if shared is not None:
        _figure_legend(fig, *shared)
        return False
    _panel_legends(fig, grid, entries)
    return True


# ---- the SVG ----------------------------------------------------------------------------------

@contextlib.contextmanager
def _style():
    with matplotlib.rc_context():
        matplotlib.style.use("default")
        matplotlib.rcParams.update(RC)
        yield


def _banner(fig, fid: str) -> None:
    """The simulated counterpart's own title (one line, or wrapped after the id to fit)."""
    text = f"{fid}: {SIMULATION_CAPTION}"
    title = fig.suptitle(text, color=SIMULATION_COLOR, fontweight="bold", fontsize="medium")
    avail = fig.get_figwidth() * fig.dpi - 2 * CLEARANCE
    width = title.get_window_extent().width
    if width > avail:
        title.set_text(SIMULATION_CAPTION)
        width = title.get_window_extent().width
        lines = SIMULATION_CAPTION
        if width > avail:
            lines = textwrap.fill(lines, max(10, int(len(lines) * avail / width)))
        title.set_text(f"{fid}:\n{lines}")


def _draw(figure: dict) -> Figure:
    """The laid-out matplotlib figure of one figure dict (call inside :func:`_style`)."""
    return _draw_laid_out(figure)[0]


def _draw_laid_out(figure: dict) -> tuple[Figure, bool]:
    """:func:`_draw`, and whether the figure was drawn (laid out) since its last change."""
    fid = figure.get("id", "?")
    panels = figure.get("panels") or []
    if not panels:
        raise FigureError(f"figure {fid}: no panels")
    rows, cols = (figure.get("layout") or [1, len(panels)])[:2]
    if rows * cols < len(panels):
        raise FigureError(f"figure {fid}: layout {rows}x{cols} cannot hold {len(panels)} panels")
    fig = Figure(figsize=(4.6 * cols, 3.4 * rows), dpi=DPI, layout="constrained")
    grid = fig.subplots(rows, cols, squeeze=False)
    axes = grid.ravel()
    for i, panel in enumerate(panels):
        _draw_panel(axes[i], panel, f"figure {fid} panel {i + 1}")
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    if figure.get("simulated"):
        _banner(fig, fid)
    return fig, _place_legends(fig, grid, panels)


_COORDINATE_ATTR = re.compile(r'\b(d|x|y)="([^"]*)"')
_LONG_DECIMAL = re.compile(rf"-?\d+\.\d{{{DECIMALS + 1},}}")


def _short(match: re.Match) -> str:
    text = f"{float(match.group()):.{DECIMALS}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _round_coordinates(svg: str) -> str:
    """Path data (``d``) and positions (``x``, ``y``) to :data:`DECIMALS` decimals (pt)."""
    return _COORDINATE_ATTR.sub(
        lambda m: f'{m.group(1)}="{_LONG_DECIMAL.sub(_short, m.group(2))}"', svg)


def render_svg(figure: dict) -> str:
    """The SVG text of one figure dict (deterministic; see the module docstring)."""
    fid = str(figure.get("id", "?"))
    title = figure.get("title") or ""
    metadata = {**METADATA, "Title": f"{fid}: {title}" if title else fid}
    with _style():
        fig, laid_out = _draw_laid_out(figure)
        buf = io.StringIO()
        if laid_out:
            # savefig would first draw the figure once more only to run the layout engine,
            # which the legend placement's last draw did; the SVG canvas's own print draws
            # (and lays out) once
            FigureCanvasSVG(fig).print_svg(buf, metadata=metadata)
        else:
            fig.savefig(buf, format="svg", metadata=metadata)
    return _round_coordinates(buf.getvalue())
