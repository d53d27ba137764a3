"""reports/figures.py layout: legends clear of the curves, simulated counterparts say so, small and
byte-stable SVG.

The legend checks read the SVG the renderer writes, not matplotlib's state: each axes group's
plotted lines (``line2d``), markers (``use``), filled regions and collections are parsed from
the path data, each legend frame (``legend_*``'s first patch) likewise, and no legend frame,
grown by :data:`MARGIN`, may meet a line segment, marker or region outline where it is visible
(inside its axes) — in any axes of the figure, the legend's own or another.  The geometry test
is matplotlib's :meth:`~matplotlib.path.Path.intersects_bbox`.
"""

from __future__ import annotations

import copy
import io
import json
import math
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.path import Path
from matplotlib.transforms import Bbox

from reports import catalogue, figures
from reports.figures import SIMULATION_CAPTION, annotate, render_svg
from reports.study import StudyOutput

SVG = "{http://www.w3.org/2000/svg}"
XLINK = "{http://www.w3.org/1999/xlink}href"
#: A legend frame must stay this far (pt) from anything plotted.  The renderer keeps
#: figures.CLEARANCE (4 pt); text metrics of the layout pass and of the SVG writer differ by
#: well under a point.
MARGIN = 1.0
_TOKEN = re.compile(r"[MLQCz]|-?\d+(?:\.\d+)?")


# ---- reading the SVG ----------------------------------------------------------------------

def _subpaths(d: str) -> list[np.ndarray]:
    """The polylines of SVG path data (M starts one, L/Q/C add their points, z closes)."""
    out, cur, cmd, nums = [], [], "M", []
    for tok in _TOKEN.findall(d) + ["M"]:
        if tok in "MLQCz":
            pts = np.array(nums, float).reshape(-1, 2) if nums else np.zeros((0, 2))
            if cmd == "M" and len(pts):
                if len(cur) > 0:
                    out.append(np.array(cur))
                cur = list(pts)
            else:
                cur.extend(pts)
            if tok == "z" and cur:
                cur.append(cur[0])
            cmd, nums = tok, []
        else:
            nums.append(float(tok))
    if cur:
        out.append(np.array(cur))
    return [p for p in out if len(p)]


def _bbox(points: np.ndarray) -> Bbox:
    return Bbox([points.min(axis=0), points.max(axis=0)])


def _on_frame(points: np.ndarray, rect: Bbox, tol: float = 0.02) -> bool:
    """All points on the edges of ``rect`` (the axes background or a spine)."""
    x, y = points[:, 0], points[:, 1]
    on_x = (np.abs(x - rect.x0) < tol) | (np.abs(x - rect.x1) < tol)
    on_y = (np.abs(y - rect.y0) < tol) | (np.abs(y - rect.y1) < tol)
    return bool(np.all(on_x | on_y))


def parse_svg(text: str) -> dict:
    """Axes (``rect``, ``lines``, ``markers``), legend frames (with the axes index, or None for
    a figure legend), the canvas size and every text string of an SVG written by the renderer."""
    root = ET.fromstring(text.encode("utf-8"))
    by_id = {e.get("id"): e for e in root.iter() if e.get("id")}
    width, height = (float(root.get(k).rstrip("pt")) for k in ("width", "height"))
    figure = by_id["figure_1"]
    axes, legends = [], []
    for group in figure.findall(f"{SVG}g"):
        gid = group.get("id", "")
        if gid.startswith("legend_"):
            legends.append((None, _legend_frame(group)))
        if not gid.startswith("axes_"):
            continue
        children = group.findall(f"{SVG}g")
        rect = _bbox(_subpaths(children[0].find(f"{SVG}path").get("d"))[0])
        lines, markers = [], []
        for child in children[1:]:
            cid = child.get("id", "")
            if cid.startswith("legend_"):
                legends.append((len(axes), _legend_frame(child)))
            elif cid.startswith("line2d_"):
                for path in child.iter(f"{SVG}path"):
                    if path.get("id") is None:  # a marker's shape in <defs> has an id
                        lines.extend(_subpaths(path.get("d")))
                for use in child.iter(f"{SVG}use"):
                    marker = by_id[use.get(XLINK).lstrip("#")]
                    radius = max(np.abs(p).max() for p in _subpaths(marker.get("d")))
                    markers.append((float(use.get("x")), float(use.get("y")), radius))
            elif cid.startswith("patch_") or "Collection" in cid:
                for path in child.iter(f"{SVG}path"):
                    polys = _subpaths(path.get("d"))
                    lines.extend(p for p in polys if not _on_frame(p, rect))
        axes.append({"rect": rect, "lines": lines, "markers": markers})
    texts = ["".join(t.itertext()) for t in root.iter(f"{SVG}text")]
    return {"width": width, "height": height, "axes": axes, "legends": legends, "texts": texts}


def _legend_frame(group) -> Bbox:
    patch = next(g for g in group.findall(f"{SVG}g") if g.get("id", "").startswith("patch_"))
    return _bbox(np.concatenate(_subpaths(patch.find(f"{SVG}path").get("d"))))


def overlaps(svg_text: str) -> list[str]:
    """What each legend frame meets (empty: every legend is clear), or falls off the canvas."""
    doc = parse_svg(svg_text)
    found = []
    for owner, frame in doc["legends"]:
        if frame.x0 < 0 or frame.y0 < 0 or frame.x1 > doc["width"] or frame.y1 > doc["height"]:
            found.append(f"legend of axes {owner} leaves the canvas: {frame.bounds}")
        grown = frame.padded(MARGIN)
        for i, ax in enumerate(doc["axes"]):
            region = Bbox.intersection(grown, ax["rect"])
            if region is None:
                continue
            for line in ax["lines"]:
                hit = (region.contains(*line[0]) if len(line) == 1
                       else Path(line).intersects_bbox(region, filled=False))
                if hit:
                    found.append(f"legend of axes {owner} covers a line of axes {i}")
                    break
            for x, y, r in ax["markers"]:
                if region.x0 - r <= x <= region.x1 + r and region.y0 - r <= y <= region.y1 + r:
                    found.append(f"legend of axes {owner} covers a marker of axes {i}")
                    break
    return found


# ---- figure records of the kinds the studies make -------------------------------------------

T = np.linspace(0.0, 30.0, 1201)


def _step(wn: float, zeta: float, t=T) -> list[float]:
    wd = wn * math.sqrt(1 - zeta ** 2)
    decay = np.exp(-zeta * wn * t)
    return (1 - decay * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))).tolist()


def _record(fid: str, panels: list[dict], layout=None, title: str = "") -> dict:
    out = StudyOutput()
    out.figure(fid, title or fid, panels, layout=layout)
    return json.loads(json.dumps(out.figures[0]))


def responses_grid() -> dict:
    """Like Figures 3.1-3.4 / 6.13: panels of step responses, the same controllers in each."""
    styles = [("Proposed", "-"), ("Tan [58] (inferred)", "--"), ("Anwar & Pan", ":"),
              ("Padhan & Majhi", "-."), ("Saxena & Hote", "-")]
    panels = []
    for k in range(6):
        panels.append({"title": f"({'abcdef'[k]})", "xlabel": "t (s)", "ylabel": "y",
                       "series": [{"label": lab, "x": T.tolist(),
                                   "y": _step(0.5 + 0.2 * j + 0.1 * k, 0.15 + 0.1 * j),
                                   "style": sty} for j, (lab, sty) in enumerate(styles)]})
    return _record("Figure 6.13", panels, layout=[2, 3])


def crowded_panel() -> dict:
    """One panel whose oscillations fill every inside place (Figure 6.10, upper +50 %)."""
    y = [np.sin(2 * math.pi * T / 1.3 + p) * (1 + 0.02 * T) for p in (0.0, 1.0, 2.0)]
    return _record("Figure 6.10", [{
        "title": "upper +50 %", "xlabel": "t (s)", "ylabel": "Δf (Hz)",
        "series": [{"label": lab, "x": T.tolist(), "y": yy.tolist(), "style": sty}
                   for lab, yy, sty in zip(("Proposed", "Tan [58]", "Anwar & Pan [59]"), y,
                                           ("-", "--", ":"), strict=True)]}], layout=[1, 1])


def limits_row() -> dict:
    """Figure 5.11-like: limit lines at the top and bottom of each panel, one look, two labels."""
    panels = []
    for name, lim in (("x", 0.5), ("theta", 0.2), ("u", None)):
        series = [{"label": f"dMc = {m} kg", "x": T.tolist(),
                   "y": (np.array(_step(1.0 + m, 0.3)) * 0.1 - 0.05).tolist(), "style": sty}
                  for m, sty in ((0, "-"), (0.5, "--"), (1, "-."), (1.9, ":"))]
        if lim is not None:
            series += [{"label": f"limit +-{lim}", "x": [0, 30], "y": [lim, lim], "style": ":",
                        "color": "gray"},
                       {"x": [0, 30], "y": [-lim, -lim], "style": ":", "color": "gray"}]
        panels.append({"title": name, "xlabel": "t (s)", "series": series})
    return _record("Figure 5.11", panels, layout=[1, 3])


def region_panel() -> dict:
    """Figure 2.4-like: a stability boundary, the filled region, test points as markers."""
    w = np.linspace(0, 1, 400)
    kp = (1 - 6 * w ** 2 + w ** 4) * 0 + 4 * (1 - w ** 2) - 1 + 0 * w
    ki = (4 * w - 4 * w ** 3) * (1 - w) * 1.5
    return _record("Figure 2.4", [{
        "title": "G = 1/(s+1)^4", "xlabel": "K_p", "ylabel": "K_i",
        "series": [{"label": "boundary", "x": kp.tolist(), "y": ki.tolist(), "style": "-"},
                   {"label": "K_i = 0", "x": [-1.5, 4.5], "y": [0, 0], "style": "--"},
                   {"label": "stable region", "x": kp.tolist(), "y": ki.tolist(), "fill": True},
                   {"label": "test points", "x": [0.3, 0.3, 1.7], "y": [-0.05, 0.15, 1.05],
                    "style": "x"},
                   {"label": "SBL-PI", "x": [0.35], "y": [0.3], "style": "o"}]}], layout=[1, 1])


def distinct_grid() -> dict:
    """Figure 5.39-like: per-panel legends whose colours mean different things per panel."""
    panels = []
    for r in range(3):
        for c, what in enumerate(("cart", "angle", "control", "weights")):
            labs = (["modified w1", "modified w2", "existing w1", "existing w2"]
                    if what == "weights" else ["modified", "existing", "fixed sum"][: 1 + r % 3])
            panels.append({"title": f"{what} {r}", "xlabel": "t (s)", "series": [
                {"label": lab, "x": T[:400].tolist(),
                 "y": (np.array(_step(1 + j + c, 0.2 + 0.1 * r, T[:400])) * (j + 1)).tolist()}
                for j, lab in enumerate(labs)]})
    return _record("Figure 5.39", panels, layout=[3, 4])


def log_and_gaps() -> dict:
    """Bode-like log axes, a gap (None) and an infinite value, and a panel without a legend."""
    w = np.logspace(-2, 2, 300)
    mag = (1 / np.sqrt(1 + w ** 2)).tolist()
    mag[100] = None
    mag[200] = "inf"
    return _record("Figure 4.3", [
        {"title": "|L|", "xscale": "log", "yscale": "log",
         "series": [{"label": "|L(jw)|", "x": w.tolist(), "y": mag},
                    {"label": "|S(jw)|", "x": w.tolist(),
                     "y": (w / np.sqrt(1 + w ** 2)).tolist(), "style": "--"}]},
        {"title": "no legend", "legend": False,
         "series": [{"label": "hidden", "x": w.tolist(), "y": np.log(w).tolist()}]},
    ], layout=[1, 2])


SYNTHETIC = [responses_grid, crowded_panel, limits_row, region_panel, distinct_grid,
             log_and_gaps]


@pytest.fixture(scope="module")
def rendered() -> dict[str, str]:
    return {make.__name__: render_svg(make()) for make in SYNTHETIC}


@pytest.mark.parametrize("name", [m.__name__ for m in SYNTHETIC])
def test_legends_are_clear_of_the_data(rendered, name):
    doc = parse_svg(rendered[name])
    assert doc["legends"], "the figure has labelled series: it must have a legend"
    assert overlaps(rendered[name]) == []


def test_shared_labels_give_one_legend_below_the_panels(rendered):
    doc = parse_svg(rendered["responses_grid"])
    assert [owner for owner, _ in doc["legends"]] == [None]  # one figure legend, no panel ones
    frame = doc["legends"][0][1]
    assert all(frame.y0 >= ax["rect"].y1 for ax in doc["axes"])  # below every panel (SVG y down)
    for label in ("Proposed", "Tan [58] (inferred)", "Saxena & Hote"):
        assert doc["texts"].count(label) == 1


def test_a_crowded_panel_gets_its_legend_outside(rendered):
    doc = parse_svg(rendered["crowded_panel"])
    (owner, frame), = doc["legends"]
    assert Bbox.intersection(frame, doc["axes"][0]["rect"]) is None


def test_panel_legends_stay_per_panel_when_a_colour_means_two_things(rendered):
    doc = parse_svg(rendered["distinct_grid"])
    assert sorted(owner for owner, _ in doc["legends"]) == list(range(12))


def test_a_panel_with_legend_false_has_no_legend(rendered):
    doc = parse_svg(rendered["log_and_gaps"])
    assert [owner for owner, _ in doc["legends"]] == [0]
    assert "hidden" not in doc["texts"]


def test_the_checker_sees_a_covered_curve():
    """The check above can fail: a legend forced over the data is reported."""
    rec = crowded_panel()
    with figures._style():
        fig = figures._draw(rec)
        ax = fig.axes[0]
        if fig.legends:
            fig.legends[0].remove()
        ax.legend(loc="center")
        buf = io.StringIO()
        fig.savefig(buf, format="svg")
    assert overlaps(buf.getvalue())


@settings(max_examples=12)  # each example lays out and writes a figure (~0.5-2 s)
@given(st.integers(1, 3), st.integers(1, 3), st.integers(1, 5), st.integers(0, 2 ** 32 - 1),
       st.booleans())
def test_legends_clear_for_random_traces(rows, cols, nseries, seed, same_labels):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 10, 300)
    panels = []
    for p in range(rows * cols):
        series = []
        for j in range(nseries):
            y = np.cumsum(rng.standard_normal(t.size)) * rng.uniform(0.01, 10)
            label = f"controller {j}" if same_labels else f"signal {p}.{j}"
            series.append({"label": label, "x": t.tolist(), "y": y.tolist(),
                           "style": ["-", "--", ":", "-.", "o"][j]})
        panels.append({"title": f"panel {p}", "series": series})
    svg = render_svg(_record("Figure 9.9", panels, layout=[rows, cols]))
    assert overlaps(svg) == []
    assert parse_svg(svg)["legends"]


# ---- simulated counterparts ---------------------------------------------------------------

def _hardware_ids() -> list[str]:
    return sorted(e.id for e in catalogue.load()
                  if e.kind == "Figure" and e.cls == "hardware-measurement")


def test_annotate_marks_declared_and_catalogued_counterparts():
    fig = responses_grid()
    out = {"figures": [dict(fig, id="Figure 9.1"), dict(fig, id="Figure 5.41"),
                       dict(fig, id="Figure 9.2")],
           "artifacts": [{"id": "Figure 9.1", "status": "simulated-counterpart", "reason": ""},
                         {"id": "Figure 9.2", "status": "regenerated", "reason": ""}]}
    annotate(out)
    got = {f["id"]: (f["status"], f["simulated"], f["caption"]) for f in out["figures"]}
    assert got == {"Figure 9.1": ("simulated-counterpart", True, SIMULATION_CAPTION),
                   "Figure 5.41": ("", True, SIMULATION_CAPTION),  # catalogue: hardware
                   "Figure 9.2": ("regenerated", False, "")}
    assert len(_hardware_ids()) >= 15


@pytest.mark.parametrize("fid", _hardware_ids())
def test_every_hardware_figure_says_simulation_in_its_own_svg(fid):
    """Whatever status a study declares, a figure the catalogue lists as a hardware
    measurement is drawn with the banner (here: declared 'regenerated' by mistake)."""
    rec = _record(fid, [{"title": "(a) output", "series": [
        {"label": "output (measured)", "x": [0, 1, 2], "y": [0, 1, 1]}]}], layout=[1, 1])
    out = {"figures": [rec], "artifacts": [{"id": fid, "status": "regenerated", "reason": ""}]}
    annotate(out)
    texts = parse_svg(render_svg(rec))["texts"]
    assert any("SIMULATION" in t and "not a hardware measurement" in t for t in texts)


def test_an_ordinary_figure_has_no_banner(rendered):
    assert not any("SIMULATION" in t for t in parse_svg(rendered["responses_grid"])["texts"])


# ---- real study records ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def study_svgs() -> dict[str, str]:
    """The figures of two cheap studies (ch2 SBL, ~1 s; ch3 QUBE counterparts, ~10 s)."""
    from reports.studies import ch2, ch3_qube

    svgs = {}
    for out in (ch2.stability_boundary_locus(ch2.SBL_SETTINGS),
                ch3_qube.experimental(ch3_qube.SETTINGS)):
        payload = json.loads(json.dumps(out.to_dict()))
        annotate(payload)
        for fig in payload["figures"]:
            svgs[fig["id"]] = (fig, render_svg(fig))
    return svgs


def test_study_figures_have_clear_legends(study_svgs):
    assert {"Figure 2.4", "Figure 3.15", "Figure 3.18"} <= set(study_svgs)
    for fid, (_fig, svg) in study_svgs.items():
        assert overlaps(svg) == [], fid


def test_study_counterparts_say_simulation(study_svgs):
    hardware = set(_hardware_ids())
    for fid, (fig, svg) in study_svgs.items():
        texts = parse_svg(svg)["texts"]
        banner = any("SIMULATION" in t for t in texts)
        assert fig["simulated"] == banner == (fid in hardware), fid
        if fid in hardware:
            assert fig["status"] == "simulated-counterpart"
            assert not [t for t in texts if "measured" in t and "simulat" not in t.lower()]


# ---- bytes -------------------------------------------------------------------------------------

def test_layout_is_byte_stable(rendered):
    """Shared legend, outside legends with widening, banner: same bytes every time."""
    for make in (responses_grid, crowded_panel, limits_row):
        rec = make()
        annotate({"figures": [rec], "artifacts": [
            {"id": rec["id"], "status": "simulated-counterpart", "reason": ""}]})
        a = render_svg(rec)
        assert a == render_svg(copy.deepcopy(rec))
        assert a != rendered[make.__name__]  # the banner


def test_layout_is_byte_stable_across_processes():
    rec = limits_row()
    code = ("import json, sys\nfrom reports.figures import render_svg\n"
            "sys.stdout.write(render_svg(json.load(sys.stdin)))")
    out = subprocess.run([sys.executable, "-c", code], input=json.dumps(rec), text=True,
                         capture_output=True, check=True, timeout=300).stdout
    assert out == render_svg(rec)


def test_coordinates_are_written_to_a_hundredth_of_a_point(rendered):
    for svg in rendered.values():
        for attr in re.findall(r'\b(?:d|x|y)="([^"]*)"', svg):
            assert not re.search(r"\d\.\d{3}", attr)


@settings(max_examples=10)  # each example writes a figure
@given(st.integers(0, 2 ** 32 - 1), st.sampled_from(["walk", "noisy sine", "step"]))
def test_simplified_path_stays_on_the_data(seed, kind):
    """path.simplify drops vertices only where the drawn line stays within 2x its threshold
    (2/9 pt, a third of a CSS pixel) of every data point, plus the 0.005 pt rounding."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 10, 1500)
    y = {"walk": np.cumsum(rng.standard_normal(t.size)),
         "noisy sine": np.sin(t) + 0.05 * rng.standard_normal(t.size),
         "step": np.array(_step(2.0, 0.3, t))}[kind]
    rec = _record("Figure 9.3", [{"legend": False, "series": [
        {"label": "y", "x": t.tolist(), "y": y.tolist()}]}], layout=[1, 1])
    with figures._style():
        fig = figures._draw(rec)
        buf = io.StringIO()
        fig.savefig(buf, format="svg")
        disp = fig.axes[0].transData.transform(np.c_[t, y])
    svg = figures._round_coordinates(buf.getvalue())
    disp[:, 1] = fig.get_figheight() * figures.DPI - disp[:, 1]  # SVG y points down
    (line,) = parse_svg(svg)["axes"][0]["lines"]
    a, b = line[:-1], line[1:]
    ab = b - a
    len2 = np.where((ab ** 2).sum(axis=1) > 0, (ab ** 2).sum(axis=1), 1.0)
    worst = 0.0
    for p in disp:
        s = np.clip(((p - a) * ab).sum(axis=1) / len2, 0.0, 1.0)
        worst = max(worst, float(np.sqrt(((a + s[:, None] * ab - p) ** 2).sum(axis=1)).min()))
    tol = 2 * figures.RC["path.simplify_threshold"] + 0.005 * math.sqrt(2)
    assert worst <= tol
    if kind == "step":
        assert len(line) < len(t) / 4  # a settled response is mostly merged away
