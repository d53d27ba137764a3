"""The Panel layout of the Section 5.6 GUI, bound to a :class:`gui.model.GuiModel`.

Panels as in 5.6.1: *System parameters* (with "more" and the initial conditions, reference and
run time; *System* shows the free-body diagram, the state-space model and the transfer
functions; *Demo* loads the example), *Controllers* (pole placement, LQR with the reference
gain, the two-loop PID with the Chapter 5 one-click designs and the cart-mass range, the
adaptive policy), *Simulation* (controller, linear/nonlinear model, saturation, Run) and
*Output* (the animation drawn to scale and the three plots drawn forward in step with it,
play/pause, speed, time slider, overlaid runs, CSV/JSON export and session load, the message
box).

The animation is paced by the browser: a Panel ``Player`` (play/pause, slower/faster, its
slider is the time slider) steps a frame index every ``FRAME_DT`` of simulated time; a small
client-side callback (``JS_FRAME``, no physics: the drawings of every frame are computed by
the model and sent once) shows frame k and cuts the animated run's data source to the samples
up to that time, so the three plots are drawn forward in step with the drawing.  A slow
browser plays slower instead of queueing frames.
"""

from __future__ import annotations

import html
import io
import json
import math

import numpy as np
import panel as pn
from bokeh.models import (
    Arrow,
    ColumnDataSource,
    HoverTool,
    LabelSet,
    NormalHead,
    Range1d,
)
from bokeh.plotting import figure

from gui.model import GuiModel
from gui.records import RAIL, SYSTEMS, _fmt_vec, fmt_poles

#: simulated time between animation frames (s); at 1x one frame every FRAME_DT of wall time
FRAME_DT = 0.05
ANIM_W = 400  # px: the drawing's frame width; its height follows the data aspect (to scale)
ANIM_TITLE = "animation (to scale), t = {t:.2f} s"
JS_FRAME = """
const fr = frames.data;
if (!fr.n || fr.n.length === 0) { return; }
const i = Math.max(0, Math.min(cb_obj.value, fr.n.length - 1));
const n = fr.n[i];
const vis = cb_obj.document.get_model_by_name('run_' + fr.rid[0]);
if (vis) {
  const d = {};
  for (const c of ['t', 'pos', 'ang', 'u']) { d[c] = full.data[c].slice(0, n); }
  vis.data = d;
}
const g = JSON.parse(fr.geo[i]);
patches.data = g.patches;
lines.data = g.lines;
points.data = g.points;
title.text = 'animation (to scale), t = ' + fr.t[i].toFixed(2) + ' s';
"""
SPEEDS = {"0.25x": 0.25, "0.5x": 0.5, "1x": 1.0, "2x": 2.0, "4x": 4.0}
AXES = {"CIPS": ("cart position x (m)", "pendulum angle θ (rad)", "control u (V)"),
        "RIPS": ("arm angle θ (rad)", "pendulum angle α (rad)", "voltage V_m (V)")}
TOOLS = "pan,box_zoom,wheel_zoom,reset,save,crosshair"
CSS = """
.pk-title h1 { font-size: 1.3em; margin: 4px 0; }
.pk-msgbox { font-family: monospace; font-size: 12px; }
.pk-msg-error { color: #b00020; }
.pk-msg-warning { color: #a15c00; }
.pk-msg-info { color: #1b4d1b; }
.pk-ferr { color: #b00020; font-size: 11px; margin-top: -6px; }
.pk-mass-ok { color: #1b4d1b; font-size: 12px; }
.pk-mass-bad { color: #b00020; font-weight: bold; font-size: 12px; }
"""
BAD_INPUT = [":host input { border: 2px solid #b00020 !important; }"]


def _plain(x):
    """Geometry as plain JSON values (finite floats; the drawings are finite by
    construction, a non-finite value becomes 0)."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_plain(v) for v in x]
    v = float(x)
    return v if math.isfinite(v) else 0.0


def _sanitise(v):
    a = np.asarray(v, float)
    return np.where(np.isfinite(a), a, np.nan)


class GuiView:
    """Widgets and figures for one session; ``layout`` is the page."""

    def __init__(self, model: GuiModel | None = None):
        pn.config.raw_css = [*pn.config.raw_css, CSS] if CSS not in pn.config.raw_css \
            else pn.config.raw_css
        self.model = model or GuiModel()
        m = self.model
        self.inputs: dict[str, pn.widgets.TextInput] = {}
        self.errors: dict[str, pn.pane.HTML] = {}
        self.run_sources: dict[int, ColumnDataSource] = {}
        self.renderers: dict[int, list] = {}
        self.anim_run = None

        # ---- header
        self.system_select = pn.widgets.RadioButtonGroup(
            name="system", options=list(SYSTEMS), value=m.system, button_type="primary",
            css_classes=["pk-system"])
        self.demo_button = pn.widgets.Button(name="Demo", button_type="success",
                                             css_classes=["pk-demo"])
        self.system_button = pn.widgets.Button(name="System", button_type="primary",
                                               css_classes=["pk-system-info"])
        # ---- parameter and controller panels (one per system, swapped)
        self.param_panels = {s: self._param_panel(s) for s in SYSTEMS}
        self.ctrl_panels = {s: self._controller_panel(s) for s in SYSTEMS}
        self.param_holder = pn.Column(self.param_panels[m.system], sizing_mode="stretch_width")
        self.ctrl_holder = pn.Column(self.ctrl_panels[m.system], sizing_mode="stretch_width")
        # ---- simulation
        self.controller_select = pn.widgets.RadioButtonGroup.from_param(
            m.param.controller, name="controller", css_classes=["pk-controller"])
        self.model_select = pn.widgets.RadioButtonGroup.from_param(
            m.param.model, name="model", css_classes=["pk-model"])
        self.saturation_box = pn.widgets.Checkbox.from_param(
            m.param.saturation, css_classes=["pk-saturation"])
        self.run_button = pn.widgets.Button(name="Run", button_type="success", width=120,
                                            css_classes=["pk-run"])
        self.clear_button = pn.widgets.Button(name="Clear runs", button_type="light",
                                              width=120, css_classes=["pk-clear"])
        sim_card = pn.Card(
            self.controller_select, self.model_select, self.saturation_box,
            pn.Row(self.run_button, self.clear_button), title="Simulation",
            collapsible=False, sizing_mode="stretch_width")

        # ---- output
        self._build_figures()
        self.player = pn.widgets.Player(
            name="time", start=0, end=1, value=0, interval=int(FRAME_DT * 1000),
            loop_policy="once", show_loop_controls=False, width=430, css_classes=["pk-player"],
            visible_buttons=["slower", "first", "pause", "play", "last", "faster"])
        self.speed_select = pn.widgets.Select(name="speed", options=list(SPEEDS), value="1x",
                                              width=80, css_classes=["pk-speed"])
        self.anim_select = pn.widgets.Select(name="animated run", options={}, width=260,
                                             css_classes=["pk-anim-run"])
        self.csv_select = pn.widgets.Select(name="run to export", options={}, width=220,
                                            css_classes=["pk-csv-run"])
        self.csv_download = pn.widgets.FileDownload(
            callback=self._csv_file, filename="run.csv", label="Export run (CSV)",
            button_type="primary", width=170, css_classes=["pk-csv"])
        self.json_download = pn.widgets.FileDownload(
            callback=self._json_file, filename="pidkit-gui-session.json",
            label="Save session (JSON)", button_type="primary", width=190,
            css_classes=["pk-json"])
        self.json_upload = pn.widgets.FileInput(accept=".json", width=240,
                                                css_classes=["pk-load"])
        self.messages = pn.pane.HTML("", css_classes=["pk-msgbox"], height=170,
                                     sizing_mode="stretch_width",
                                     styles={"overflow-y": "auto", "border": "1px solid #ccc",
                                             "padding": "4px"})
        output = pn.Column(
            pn.Row(pn.Column(self.anim_pane, self.player,
                             pn.Row(self.speed_select, self.anim_select)),
                   pn.Column(self.plot_panes[0], self.plot_panes[1], self.plot_panes[2],
                             sizing_mode="stretch_width"),
                   sizing_mode="stretch_width"),
            pn.Row(self.csv_select, self.csv_download, self.json_download,
                   pn.Column(pn.pane.HTML("Load session (JSON):"), self.json_upload)),
            name="Output")
        self.system_tab = pn.Column(pn.pane.HTML("<p>Press <b>System</b> to show the "
                                                 "free-body diagram, the state-space model "
                                                 "and the transfer functions.</p>"),
                                    name="System", css_classes=["pk-system-tab"])
        self.tabs = pn.Tabs(output, self.system_tab, dynamic=False, css_classes=["pk-tabs"])

        header = pn.Row(
            pn.pane.Markdown("# pidkit: cart and rotary inverted pendulum (thesis 5.6)",
                             css_classes=["pk-title"]),
            self.system_select, self.demo_button, self.system_button)
        left = pn.Column(self.param_holder, self.ctrl_holder, sim_card, width=420)
        right = pn.Column(self.tabs, pn.pane.HTML("<b>Messages</b>"), self.messages,
                          sizing_mode="stretch_width")
        self.layout = pn.Column(header, pn.Row(left, right), sizing_mode="stretch_width")

        # ---- bindings
        self.system_select.param.watch(self._on_system, "value")
        self.demo_button.on_click(lambda e: self._do("Demo", m.load_demo))
        self.system_button.on_click(lambda e: self._do("System", self._show_system))
        self.run_button.on_click(lambda e: self._do("Run", self._run))
        self.clear_button.on_click(lambda e: self._do("Clear", self._clear))
        self.speed_select.param.watch(self._on_speed, "value")
        self.frames_src = ColumnDataSource({"n": [], "t": [], "geo": [], "rid": []},
                                           name="anim_frames")
        self.full_src = ColumnDataSource({"t": [], "pos": [], "ang": [], "u": []},
                                         name="anim_full")
        self.player.jscallback(value=JS_FRAME, args={
            "frames": self.frames_src, "full": self.full_src, "title": self.anim_fig.title,
            "patches": self.anim_src["patches"], "lines": self.anim_src["lines"],
            "points": self.anim_src["points"]})
        self.anim_select.param.watch(self._on_anim_select, "value")
        self.json_upload.param.watch(self._on_upload, "value")
        m.param.watch(self._on_messages, "messages")
        m.param.watch(self._on_field_errors, "field_errors")
        m.param.watch(self._on_runs, "runs")
        m.param.watch(self._on_designs, "designs")
        m.param.watch(self._on_mass, "mass_range")
        m.param.watch(lambda e: self.system_select.param.update(value=e.new), "system")
        for s in SYSTEMS:
            c = m.controller_params[s]
            for name in ("Kp1", "Ki1", "Kd1", "Kp2", "Ki2", "Kd2"):
                c.param.watch(self._on_gain_edit, name)
        self._on_messages()
        self._on_runs()

    # ---------------------------------------------------------------------- helpers
    def _do(self, what, fn):
        with self.model.action(what):
            fn()

    def _text_input(self, obj, f, key, width=None) -> pn.Column:
        label = f"{f.label} ({f.unit})" if f.unit else f.label
        w = pn.widgets.TextInput.from_param(obj.param[f.name], name=label, description=f.doc,
                                            css_classes=[f"pk-f-{key.replace('.', '-')}"],
                                            width=width or 180)
        err = pn.pane.HTML("", css_classes=["pk-ferr", f"pk-e-{key.replace('.', '-')}"],
                           visible=False, width=width or 180)
        self.inputs[key] = w
        self.errors[key] = err
        return pn.Column(w, err, margin=0)

    def _grid(self, items, ncols=2):
        rows = [pn.Row(*items[i:i + ncols], margin=0) for i in range(0, len(items), ncols)]
        return pn.Column(*rows, margin=0)

    def _param_panel(self, s: str) -> pn.Card:
        m = self.model
        obj = m.system_params[s]
        fields = m.fields[s]
        main = [self._text_input(obj, f, f"{s}.system.{f.name}") for f in fields
                if f.group == "main"]
        more = [self._text_input(obj, f, f"{s}.system.{f.name}") for f in fields
                if f.group == "more"]
        run = [self._text_input(obj, f, f"{s}.system.{f.name}") for f in fields
               if f.group == "run"]
        items = [self._grid(main)]
        if s == "CIPS":
            self.mass_pane = pn.pane.HTML("", css_classes=["pk-mass"],
                                          sizing_mode="stretch_width")
            items.append(self.mass_pane)
        items.append(pn.Card(self._grid(more), title="more", collapsed=True,
                             sizing_mode="stretch_width", css_classes=[f"pk-more-{s}"]))
        items.append(pn.pane.HTML("<b>Initial conditions, reference, run time</b>"))
        items.append(self._grid(run))
        return pn.Card(*items, title=f"System parameters ({s})", collapsible=False,
                       sizing_mode="stretch_width")

    def _controller_panel(self, s: str) -> pn.Card:
        m = self.model
        obj = m.controller_params[s]
        fdict = {f.name: f for f in m.controller_fields[s]}

        def fi(name, width=None):
            return self._text_input(obj, fdict[name], f"{s}.controller.{name}", width)

        self.__dict__.setdefault("design_panes", {})
        panes = {k: pn.pane.HTML("", css_classes=[f"pk-out-{s}-{k}"],
                                 sizing_mode="stretch_width")
                 for k in ("pole", "lqr", "pid")}
        self.design_panes[s] = panes
        b_pole = pn.widgets.Button(name="Design (pole placement)", css_classes=["pk-b-pole"])
        b_lqr = pn.widgets.Button(name="Design (LQR)", css_classes=["pk-b-lqr"])
        b_pid = pn.widgets.Button(name="Check PID", css_classes=["pk-b-pid"])
        b_pole.on_click(lambda e: self._do("pole placement", m.design_pole_placement))
        b_lqr.on_click(lambda e: self._do("LQR", m.design_lqr))
        b_pid.on_click(lambda e: self._do("PID", m.design_pid))
        track = pn.widgets.Checkbox.from_param(m.param.tracking,
                                               css_classes=[f"pk-tracking-{s}"])
        sections = [
            ("Pole placement", [fi("poles", 380), b_pole, panes["pole"]]),
            ("LQR", [pn.Row(fi("Q", 230), fi("R", 120)), b_lqr, panes["lqr"]]),
        ]
        gains = self._grid([fi(n, 120) for n in ("Kp1", "Ki1", "Kd1", "Kp2", "Ki2", "Kd2")],
                           3)
        pid_items = [gains, fi("N", 180)]
        one_click = []
        if s == "CIPS":
            b_lqrpid = pn.widgets.Button(name="LQR-PID [1]", css_classes=["pk-b-lqrpid"])
            b_qr = pn.widgets.Button(name="QRAWCP-PID", css_classes=["pk-b-qrawcp"])
            b_sbl = pn.widgets.Button(name="SBL/Kharitonov PID", css_classes=["pk-b-sbl"])
            b_lqrpid.on_click(lambda e: self._do("LQR-PID [1]", m.preset_lqr_pid))
            b_qr.on_click(lambda e: self._do("QRAWCP-PID", m.design_qrawcp))
            b_sbl.on_click(lambda e: self._do("SBL/Kharitonov PID", m.design_sbl))
            one_click = [pn.Row(b_lqrpid, b_qr, b_sbl),
                         pn.Row(fi("qr_Kd1", 120), fi("qr_Kd2", 120), fi("kh_delta", 120))]
        else:
            b_qr = pn.widgets.Button(name="QRAWCP-PID (SIMO, 3.6.3)",
                                     css_classes=["pk-b-qrawcp"])
            b_qr.on_click(lambda e: self._do("QRAWCP-PID", m.design_qrawcp))
            one_click = [pn.Row(b_qr)]
        sections.append(("PID (two loops, [1])", [*pid_items, *one_click, b_pid,
                                                  panes["pid"]]))
        if s == "CIPS":
            adapt = [pn.widgets.Select.from_param(m.param.candidate1, css_classes=["pk-c1"]),
                     pn.widgets.Select.from_param(m.param.candidate2, css_classes=["pk-c2"]),
                     pn.Row(fi("alpha", 120),
                            pn.widgets.Select.from_param(m.param.policy, width=120))]
            sections.append(("Adaptive policy (two candidates)", adapt))
        acc = pn.Accordion(*[(title, pn.Column(*items, sizing_mode="stretch_width"))
                             for title, items in sections],
                           active=[1], sizing_mode="stretch_width",
                           css_classes=[f"pk-acc-{s}"])
        return pn.Card(track, acc, title="Controllers", collapsible=False,
                       sizing_mode="stretch_width")

    # ---------------------------------------------------------------------- figures
    def _build_figures(self):
        s = self.model.system
        self.anim_fig = figure(frame_width=ANIM_W, frame_height=ANIM_W, tools=TOOLS,
                               x_range=Range1d(-1, 1), y_range=Range1d(-1, 1),
                               title=ANIM_TITLE.format(t=0.0), name="anim_fig")
        self.anim_src = {k: ColumnDataSource(data=v, name=f"anim_{k}") for k, v in
                         (("patches", {"xs": [], "ys": []}), ("lines", {"xs": [], "ys": []}),
                          ("points", {"x": [], "y": [], "size": []}))}
        self.anim_fig.patches("xs", "ys", source=self.anim_src["patches"],
                              fill_color="#8fa9c9", line_color="#2b4a70")
        self.anim_fig.multi_line("xs", "ys", source=self.anim_src["lines"], line_width=4,
                                 line_color="#333")
        self.anim_fig.scatter("x", "y", size="size", source=self.anim_src["points"],
                              fill_color="#c0392b", line_color="#222")
        self.rail = self.anim_fig.line([-RAIL, RAIL], [0.0, 0.0], line_width=3,
                                       line_color="#777")
        self.anim_fig.xaxis.axis_label = "m"
        self._set_anim_range(s)
        self.plots = []
        shared = None
        for k, lab in enumerate(AXES[s]):
            f = figure(height=200, sizing_mode="stretch_width", tools=TOOLS,
                       x_range=shared if shared is not None else Range1d(0, 10),
                       y_range=Range1d(-1, 1),
                       title=lab, name=f"plot_{k}")
            f.yaxis.axis_label = lab
            f.xaxis.axis_label = "t (s)"
            f.add_tools(HoverTool(tooltips=[("run", "$name"), ("t", "@t{0.000}"),
                                            ("value", "$y{0.0000}")]))
            shared = shared if shared is not None else f.x_range
            self.plots.append(f)
        self.anim_pane = pn.pane.Bokeh(self.anim_fig)
        self.plot_panes = [pn.pane.Bokeh(f, sizing_mode="stretch_width") for f in self.plots]

    def _set_anim_range(self, s):
        """Fixed ranges with the frame's pixel aspect equal to the data aspect: the drawing is
        to scale (``match_aspect`` acts on data ranges only)."""
        m = self.model
        try:
            v = m.system_values(s)
        except Exception:  # noqa: BLE001 - a bad field: keep the defaults
            v = None
        if s == "CIPS":
            L = v["L"] if v else 0.4
            x0, x1, y0, y1 = -0.75, 0.75, -0.12, max(0.7, L + 0.3)
            self.rail.visible = True
        else:
            R = (v["Lr"] + v["Lp"]) if v else 0.214
            x0, x1, y0, y1 = -1.3 * R, 1.3 * R, -0.8 * R, 1.2 * R
            self.rail.visible = False
        self.anim_fig.x_range.update(start=x0, end=x1)
        self.anim_fig.y_range.update(start=y0, end=y1)
        self.anim_fig.frame_height = int(round(ANIM_W * (y1 - y0) / (x1 - x0)))

    def _fit_ranges(self):
        """Fixed y ranges covering every shown run (no auto-ranging on every frame)."""
        runs = [r for r in self.model.runs if r.system == self.model.system]
        for f, col in zip(self.plots, ("position", "angle", "u"), strict=True):
            vals = [np.asarray(getattr(r, col), float) for r in runs]
            vals = np.concatenate([v[np.isfinite(v)] for v in vals]) if vals else np.zeros(1)
            lo, hi = (float(vals.min()), float(vals.max())) if vals.size else (-1.0, 1.0)
            pad = 0.08 * (hi - lo) if hi > lo else max(abs(hi), 1e-3)
            f.y_range.update(start=lo - pad, end=hi + pad)

    # ---------------------------------------------------------------------- callbacks
    def _on_system(self, event):
        if self.model.system != event.new:
            self.model.system = event.new
        self._apply_system()
        self.model.say(f"system: {self.model.system}")

    def _apply_system(self):
        m = self.model
        self._pause()
        s = m.system
        self.param_holder.objects = [self.param_panels[s]]
        self.ctrl_holder.objects = [self.ctrl_panels[s]]
        for f, lab in zip(self.plots, AXES[s], strict=True):
            f.title.text = lab
            f.yaxis.axis_label = lab
        self._set_anim_range(s)
        self._clear_anim()
        self._on_runs()

    def _show_system(self):
        info = self.model.system_info()
        fbd = self._fbd_figure(info["fbd"], info["system"])
        latex = [pn.Column(*[pn.pane.LaTeX(rf"${part}$", renderer="mathjax",
                                           sizing_mode="stretch_width",
                                           css_classes=[f"pk-tex-{k}"])
                             for part in info[k].split(r"\\ ")])
                 for k in ("state_space_symbolic", "state_space_numeric", "tf_symbolic",
                           "tf_numeric")]
        self.system_tab.objects = [
            pn.pane.HTML(f"<h3>{info['system']}: free-body diagram, state-space model, "
                         "transfer functions</h3>"),
            pn.Row(pn.pane.Bokeh(fbd), pn.pane.HTML(
                f"<p>{html.escape(info['notes'])}</p><p>Open-loop poles: "
                f"{html.escape(info['open_loop_poles'])}</p>", width=380)),
            pn.pane.HTML("<b>State space (symbolic, derive.models)</b>"), latex[0],
            pn.pane.HTML("<b>State space at the current parameters</b>"), latex[1],
            pn.pane.HTML("<b>Transfer functions (symbolic)</b>"), latex[2],
            pn.pane.HTML("<b>Transfer functions at the current parameters</b>"), latex[3],
        ]
        self.tabs.active = 1

    def _fbd_figure(self, fbd, system):
        d = fbd["drawing"]
        f = figure(width=460, height=400, match_aspect=True, tools="pan,wheel_zoom,reset,save",
                   title="free-body diagram (drawn from the parameters)", name="fbd_fig")
        f.patches("xs", "ys", source=ColumnDataSource(d["patches"]), fill_color="#8fa9c9",
                  line_color="#2b4a70")
        f.multi_line("xs", "ys", source=ColumnDataSource(d["lines"]), line_width=4,
                     line_color="#333")
        f.scatter("x", "y", size="size", source=ColumnDataSource(d["points"]),
                  fill_color="#c0392b")
        a = fbd["arrows"]
        src = ColumnDataSource(a)
        f.add_layout(Arrow(end=NormalHead(size=9, fill_color="#0b6e4f"), x_start="x0",
                           y_start="y0", x_end="x1", y_end="y1", source=src,
                           line_color="#0b6e4f", line_width=2))
        f.add_layout(LabelSet(x="x1", y="y1", text="label", source=src, text_font_size="10pt",
                              x_offset=4, y_offset=-4))
        f.add_layout(LabelSet(x="x", y="y", text="text",
                              source=ColumnDataSource(fbd["labels"]), text_font_size="10pt",
                              text_color="#555"))
        if system == "CIPS":
            f.line([-0.6, 0.6], [0, 0], line_width=2, line_color="#777")
        return f

    def _run(self):
        run = self.model.run()
        if run is not None:
            self.tabs.active = 0

    def _clear(self):
        self._pause()
        self.model.runs = [r for r in self.model.runs if r.system != self.model.system]
        self._clear_anim()
        self.model.say("runs cleared")

    def _on_messages(self, *_):
        rows = []
        for msg in reversed(self.model.messages[-60:]):
            rows.append(f'<div class="pk-msg pk-msg-{msg.level}">[{msg.level}] '
                        f"{html.escape(msg.text)}</div>")
        self.messages.object = "".join(rows) or "<i>no messages</i>"

    def _on_field_errors(self, *_):
        fe = self.model.field_errors
        for key, w in self.inputs.items():
            err = self.errors[key]
            if key in fe:
                err.object = html.escape(fe[key])
                err.visible = True
                w.stylesheets = BAD_INPUT
            elif err.visible:
                err.object = ""
                err.visible = False
                w.stylesheets = []

    def _on_designs(self, *_):
        for d in self.model.designs.values():
            s = d.system
            kind = {"pole": "pole", "lqr": "lqr"}.get(d.kind, "pid")
            text = ""
            if d.K is not None:
                text += f"K = {_fmt_vec(d.K)}"
                if d.nbar is not None:
                    text += f"; reference gain {d.nbar:.5g}"
                text += "<br>"
            if d.gains is not None and kind == "pid":
                text += f"{html.escape(d.label)}: {_fmt_vec(d.gains)}<br>"
            if d.poles:
                text += f"closed-loop poles: {html.escape(fmt_poles(d.poles))}"
            if d.notes and kind == "pid":
                text += "<br>" + "<br>".join(html.escape(n) for n in d.notes)
            self.design_panes[s][kind].object = f"<div>{text}</div>"

    def _on_mass(self, *_):
        mr = self.model.mass_range
        if not mr:
            self.mass_pane.object = ""
            return
        cls = "pk-mass-ok" if mr["stable"] else "pk-mass-bad"
        warn = "" if mr["stable"] else f" — M = {mr['M']:g} kg is OUTSIDE"
        self.mass_pane.object = (f'<div class="{cls}">cart-mass range of the PID '
                                 f"(Routh/Krishnamurthi, 5.4): {html.escape(mr['text'])}"
                                 f"{warn}</div>")

    def _on_gain_edit(self, event):
        m = self.model
        if event.old != event.new and not getattr(m, "_setting_pid", False):
            origin = m.pid_origin.get(m.system, "")
            if origin and not origin.endswith("(edited)") and origin != "PID":
                m.pid_origin[m.system] = "PID (edited)"

    # -------------------------------------------------------------------- runs/plots
    def _on_runs(self, *_):
        """The runs changed: redraw their lines.  On the server the Bokeh models are changed on
        the next tick of the event loop, under the document lock (``pn.state.execute(...,
        schedule=True)``): a Run click can arrive while Panel processes the player's frame
        events without the lock, and adding renderers there fails in Bokeh ("_pending_writes
        should be non-None ..."); without a server session it runs at once."""
        pn.state.execute(self._update_runs, schedule=True)

    def _update_runs(self):
        m = self.model
        runs = [r for r in m.runs if r.system == m.system]
        ids = {r.id for r in runs}
        for rid in list(self.renderers):
            if rid not in ids:
                for f, rend in zip(self.plots, self.renderers.pop(rid), strict=True):
                    f.renderers = [x for x in f.renderers if x is not rend]
                self.run_sources.pop(rid, None)
        new = [r for r in runs if r.id not in self.renderers]
        for r in runs:
            if r.id in self.renderers:
                continue
            src = ColumnDataSource(self._run_data(r, len(r.t)), name=f"run_{r.id}")
            self.run_sources[r.id] = src
            rends = []
            for f, col in zip(self.plots, ("pos", "ang", "u"), strict=True):
                rends.append(f.line("t", col, source=src, line_color=r.color, line_width=2,
                                    legend_label=r.label, name=r.label))
                f.legend.click_policy = "hide"
                f.legend.location = "top_right"
                f.legend.label_text_font_size = "8pt"
            self.renderers[r.id] = rends
        opts = {r.label: r.id for r in runs}
        if runs:
            tmax = max(float(r.t[-1]) for r in runs)
            self.plots[0].x_range.start, self.plots[0].x_range.end = 0.0, tmax
        if new:
            last = new[-1]
            # options and value in ONE update: set one after the other, the browser's select
            # could send back its previous value after the options arrive and restart the
            # animation of the older run (seen in the browser test under load)
            self.csv_select.param.update(options=opts, value=last.id)
            self.anim_select.param.update(options=opts, value=last.id)  # starts its animation
            if self.anim_run is None or self.anim_run.id != last.id:
                self._animate(last)
        else:
            self.anim_select.options = opts
            self.csv_select.options = opts
            if not runs:
                self._clear_anim()

    def _run_data(self, r, k):
        return {"t": r.t[:k], "pos": _sanitise(r.position[:k]),
                "ang": _sanitise(r.angle[:k]), "u": _sanitise(r.u[:k])}

    def _on_anim_select(self, event):
        rid = event.new
        run = next((r for r in self.model.runs if r.id == rid), None)
        if run is not None and (self.anim_run is None or self.anim_run.id != rid):
            self._animate(run)

    def _animate(self, run):
        """Animate ``run`` from t = 0: its lines are redrawn forward (the run animated before
        is drawn in full again)."""
        old = self.anim_run
        if old is not None and old.id in self.run_sources:
            self.run_sources[old.id].data = self._run_data(old, len(old.t))
        self.anim_run = run
        t = run.t
        step = max(1, int(round(FRAME_DT / (t[1] - t[0])))) if t.size > 1 else 1
        idx = list(range(0, t.size, step))
        if idx[-1] != t.size - 1:
            idx.append(t.size - 1)
        geo = [json.dumps(_plain(self.model.geometry(run, k))) for k in idx]
        self.full_src.data = self._run_data(run, len(t))
        self.frames_src.data = {"n": [k + 1 for k in idx], "t": [float(t[k]) for k in idx],
                                "geo": geo, "rid": [run.id] * len(idx)}
        if run.id in self.run_sources:
            self.run_sources[run.id].data = self._run_data(run, 1)
        g = self.model.geometry(run, 0)
        for name, src in self.anim_src.items():
            src.data = g[name]
        self.anim_fig.title.text = ANIM_TITLE.format(t=0.0)
        self._fit_ranges()
        self.player.param.update(end=len(idx) - 1, value=0)
        self._play()

    def _clear_anim(self):
        self._pause()
        self.anim_run = None
        for src in self.anim_src.values():
            src.data = {c: [] for c in src.data}
        self.frames_src.data = {c: [] for c in self.frames_src.data}
        self.full_src.data = {c: [] for c in self.full_src.data}
        self.anim_fig.title.text = ANIM_TITLE.format(t=0.0)

    def _play(self):
        if self.anim_run is not None:
            self.player.direction = 1

    def _pause(self):
        self.player.direction = 0

    def _on_speed(self, event):
        self.player.interval = max(10, int(round(FRAME_DT * 1000 / SPEEDS[event.new])))

    # ---------------------------------------------------------------------- files
    def _selected_run(self, select):
        rid = select.value
        return next((r for r in self.model.runs if r.id == rid), None)

    def _csv_file(self):
        run = self._selected_run(self.csv_select)
        if run is None:
            self.model.say("export: no run to export yet (press Run)", "warning")
            return io.StringIO("")
        self.csv_download.filename = f"pidkit-run-{run.id}.csv"
        self.model.say(f"exported {run.label} as CSV")
        return io.StringIO(self.model.run_csv(run))

    def _json_file(self):
        text = ""
        with self.model.action("save session"):
            text = self.model.session_json()
            self.model.say("session saved as JSON")
        return io.StringIO(text)

    def _on_upload(self, event):
        if not event.new:
            return
        self._pause()

        def load():
            for rid in list(self.renderers):
                for f, rend in zip(self.plots, self.renderers.pop(rid), strict=True):
                    f.renderers = [x for x in f.renderers if x is not rend]
            self.run_sources.clear()
            self.anim_run = None
            self.model.load_session(event.new)
            self._apply_system()
            self._on_designs()

        self._do("load session", load)
