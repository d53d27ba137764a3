"""State and logic of the Section 5.6 GUI: one :class:`GuiModel` per browser session.

The model holds what the user typed (``param`` classes of text fields, so that every number
goes through the project's parser :func:`derive.parse.parse_number` and bad input becomes a
message, never an exception), the designs, the simulated runs and the message box; every
computation is pidkit's own:

- models: :mod:`derive.models.cips` / :mod:`derive.models.rips` (symbolic state space and
  transfer functions for the *System* view), :mod:`numeric.cips` / :mod:`numeric.rips`
  (numbers, Table 5.1 / Table B.1 defaults);
- designs: pole placement (:func:`scipy.signal.place_poles`), LQR (:func:`numeric.lqr.lqr`),
  the reference gain (:func:`numeric.pendulum_loop.reference_gain`), the two-loop PID of [1]
  (5.17), the QRAWCP-PID of 5.5.4 (:func:`numeric.qrawcp.solve_simo`, the steps of
  ``reports/studies/ch5_qrawcp.py``'s corrected design), the SBL/Kharitonov PID of 5.5.1
  ((5.18), checked by Kharitonov's theorem on each loop's interval polynomial,
  :func:`numeric.kharitonov.loop_intervals` + :func:`numeric.kharitonov.robustly_stable`,
  which is the common stable region of the four Kharitonov SBL polynomials of Figures
  5.14-5.15), the Routh/Krishnamurthi cart-mass range (:func:`derive.cips_mass.mass_bound`), the
  RIPS SIMO QRAWCP pair (:func:`numeric.rips.simo_qrawcp`);
- simulation: :func:`numeric.pendulum_loop.simulate` (linear or nonlinear model, actuator
  saturation) for pole placement, LQR and PID; the adaptive policy with two candidates by
  :func:`numeric.adaptive.simulate_adaptive_cips_designs` (linear model: that simulator has no
  nonlinear plant and no saturation, and the GUI says so).

Glue only: the interval bounds of the Kharitonov check are the thesis's (5.79)/(5.82) (each
parameter occurrence bounded on its own), :mod:`numeric.cips_intervals` as in
``reports/studies/ch5_robust.py``.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math

import numpy as np
import param

from derive.errors import InputError
from gui.drawing import _cips_info, _rips_info, cips_drawing, rips_drawing
from gui.records import (
    CANDIDATES,
    CONTROLLERS,
    MAX_RUNS,
    MODELS,
    PALETTE,
    RAIL,
    RIPS_LAM_MULTIPLE,
    SESSION_FORMAT,
    SESSION_VERSION,
    SYSTEMS,
    Design,
    Message,
    Run,
    _cips_fields,
    _controller_fields,
    _fmt_vec,
    _parameterized,
    _rips_fields,
    fmt_poles,
    number,
    parse_poles,
    vector,
)


# ---------------------------------------------------------------------------- the model
class GuiModel(param.Parameterized):
    """One GUI session (see the module docstring).  The view watches ``runs``, ``messages``,
    ``designs``, ``field_errors``, ``info_version`` and ``system``."""

    system = param.Selector(default="CIPS", objects=list(SYSTEMS), label="system")
    controller = param.Selector(default="LQR", objects=list(CONTROLLERS), label="controller")
    model = param.Selector(default="nonlinear", objects=list(MODELS), label="model")
    saturation = param.Boolean(default=True, label="actuator saturation")
    tracking = param.Boolean(default=True, label="reference tracking (scaled reference)")
    candidate1 = param.Selector(default=CANDIDATES[0], objects=list(CANDIDATES),
                                label="candidate 1")
    candidate2 = param.Selector(default=CANDIDATES[1], objects=list(CANDIDATES),
                                label="candidate 2")
    policy = param.Selector(default="raw", objects=["raw", "modified"], label="policy")
    runs = param.List(default=[])
    messages = param.List(default=[])
    designs = param.Dict(default={})
    field_errors = param.Dict(default={})
    mass_range = param.Dict(default={})
    info_version = param.Integer(default=0)

    def __init__(self, **kw):
        super().__init__(**kw)
        self.fields = {"CIPS": _cips_fields(), "RIPS": _rips_fields()}
        self.system_params = {
            s: _parameterized(f"{s}Parameters", self.fields[s])() for s in SYSTEMS}
        self.controller_fields = {s: _controller_fields(s) for s in SYSTEMS}
        self.controller_params = {
            s: _parameterized(f"{s}Controllers", self.controller_fields[s])() for s in SYSTEMS}
        self._next_id = 1
        self._setting_pid = False
        self.pid_origin = {s: ("LQR-PID [1] (5.17)" if s == "CIPS" else "PID") for s in SYSTEMS}
        self.qrawcp_gains: dict = {}

    # --------------------------------------------------------------- messages and errors
    def say(self, text: str, level: str = "info") -> None:
        self.messages = [*self.messages[-199:], Message(level, " ".join(str(text).split()))]

    @contextlib.contextmanager
    def action(self, what: str):
        """Run a user action: an :class:`InputError` (or a numerical failure) becomes an error
        message; nothing escapes to the page.  Yields a dict whose ``ok`` says whether the
        action completed."""
        from derive.errors import NumericalError
        from reports.cli import numeric_guard

        state = {"ok": False}
        try:
            with numeric_guard():
                yield state
            state["ok"] = True
        except NumericalError as exc:
            self.say(f"{what}: {exc}", "error")
        except InputError as exc:
            self.say(f"{what}: {exc}", "error")
        except Exception as exc:  # an internal error: one line, never a traceback
            self.say(f"{what}: internal error ({type(exc).__name__}: "
                     f"{' '.join(str(exc).split())})", "error")

    def _clear_errors(self, names) -> None:
        fe = {k: v for k, v in self.field_errors.items() if k not in set(names)}
        if fe != self.field_errors:
            self.field_errors = fe

    def _field_error(self, key: str, text: str) -> None:
        self.field_errors = {**self.field_errors, key: text}

    # ------------------------------------------------------------------------ values
    def _values(self, fields, obj, prefix: str, names=None) -> dict:
        """Parse the named fields (all when ``names`` is None); collect every bad field in
        ``field_errors`` and raise one InputError naming them."""
        out, bad = {}, []
        keys = []
        for f in fields:
            if names is not None and f.name not in names:
                continue
            key = f"{prefix}.{f.name}"
            keys.append(key)
            text = str(getattr(obj, f.name)).strip()
            try:
                if f.check == "positive_or_blank" and text == "":
                    out[f.name] = None
                    continue
                if f.name in ("poles", "Q"):
                    out[f.name] = text
                    continue
                v = number(text, f.label)
                if f.check in ("positive", "positive_or_blank") and v <= 0:
                    raise InputError(f"{f.label} must be positive, got {text}")
                if f.check == "nonneg" and v < 0:
                    raise InputError(f"{f.label} must be >= 0, got {text}")
                out[f.name] = v
            except InputError as exc:
                bad.append((key, str(exc)))
        self._clear_errors(keys)
        for key, msg in bad:
            self._field_error(key, msg)
        if bad:
            raise InputError("; ".join(m for _, m in bad))
        return out

    def system_values(self, system: str | None = None) -> dict:
        s = system or self.system
        return self._values(self.fields[s], self.system_params[s], f"{s}.system")

    def controller_values(self, names, system: str | None = None) -> dict:
        s = system or self.system
        return self._values(self.controller_fields[s], self.controller_params[s],
                            f"{s}.controller", set(names))

    def cips_params(self, v: dict | None = None):
        from numeric.cips import Params

        v = v or self.system_values("CIPS")
        return Params(Mc=v["M"], m=v["m"], l=v["L"], J=v["J"], g=v["g"], b=v["b"], d=v["d"],
                      ka=v["ka"])

    def rips_params(self, v: dict | None = None) -> dict:
        from numeric.rips import resolve

        v = v or self.system_values("RIPS")
        p = {k: v[k] for k in ("Mr", "Mp", "Lp", "Lr", "Rm", "kt", "km", "Dr", "Dp", "g")}
        for k in ("Jr", "Jp"):
            if v.get(k) is not None:
                p[k] = v[k]
        return resolve(p)

    def plant(self, system: str | None = None):
        from numeric import pendulum_loop as pl

        s = system or self.system
        if s == "CIPS":
            return pl.cips_plant(self.cips_params())
        return pl.rips_plant(self.rips_params())

    def u_limit(self, system: str | None = None) -> float:
        s = system or self.system
        v = self.system_values(s)
        return v["F_max"] / v["ka"] if s == "CIPS" else v["V_max"]

    # ------------------------------------------------------------------------ demo
    def load_demo(self) -> None:
        """The example of the thesis's Chapter 5 / Section 3.6 simulations: Table 5.1 (Table
        B.1), θ(0) = 0.1 rad, 10 s, Q = I, R = 1, the LQR-PID of [1] (5.17) with N = 100
        (CIPS) or the SIMO QRAWCP pair from the LQR poles (RIPS), the nonlinear model."""
        s = self.system
        for f in self.fields[s]:
            setattr(self.system_params[s], f.name, f.default)
        for f in self.controller_fields[s]:
            setattr(self.controller_params[s], f.name, f.default)
        self._clear_errors([k for k in self.field_errors if k.startswith(f"{s}.")])
        self.model = "nonlinear"
        self.saturation = True
        self.tracking = True
        self.candidate1, self.candidate2 = CANDIDATES[0], CANDIDATES[1]
        self.policy = "raw"
        if s == "RIPS":
            with self.action("demo"):
                self.design_qrawcp()
        else:
            self.pid_origin["CIPS"] = CANDIDATES[0]
        self.controller = "LQR"
        with self.action("demo"):
            self.design_lqr()
        self.say(f"Demo loaded ({'Table 5.1' if s == 'CIPS' else 'Table B.1'}, θ(0) = 0.1 rad, "
                 "10 s, Q = I, R = 1, nonlinear model, actuator saturation on). Press Run.")

    # ----------------------------------------------------------------------- designs
    def _store(self, d: Design) -> Design:
        self.designs = {**self.designs, f"{d.system}:{d.kind}": d}
        return d

    def _tracking_gain(self, plant, K) -> float:
        from numeric.pendulum_loop import reference_gain

        return reference_gain(plant.A, plant.B, K, plant.tracked) if self.tracking else 1.0

    def design_pole_placement(self) -> Design:
        """K placing the four desired poles on the linear model (scipy.signal.place_poles)."""
        import scipy.signal

        s = self.system
        plant = self.plant()
        v = self.controller_values(["poles"])
        try:
            poles = parse_poles(v["poles"], "desired poles")
        except InputError as exc:
            self._field_error(f"{s}.controller.poles", str(exc))
            raise
        try:
            res = scipy.signal.place_poles(plant.A, plant.B, np.array(poles))
        except (ValueError, np.linalg.LinAlgError) as exc:
            raise InputError(f"pole placement failed: {' '.join(str(exc).split())}") from None
        K = np.asarray(res.gain_matrix, float).reshape(-1)
        achieved = np.linalg.eigvals(plant.A - plant.B @ K.reshape(1, -1))
        nbar = self._tracking_gain(plant, K)
        d = Design("pole", "pole placement", s, K=K.tolist(), nbar=float(nbar),
                   poles=list(achieved), notes=[f"desired poles {fmt_poles(poles)}"])
        if max(p.real for p in poles) >= 0:
            self.say("pole placement: a desired pole is not in the left half-plane: the "
                     "closed loop is unstable", "warning")
        self.say(f"pole placement: K = {_fmt_vec(K)}, closed-loop poles {fmt_poles(achieved)}"
                 + (f", reference gain {nbar:.4g}" if self.tracking else ""))
        return self._store(d)

    def _q_matrix(self, text: str) -> np.ndarray:
        s = self.system
        try:
            q = vector(text, "Q", (4, 16))
        except InputError as exc:
            self._field_error(f"{s}.controller.Q", str(exc))
            raise
        return np.diag(q) if len(q) == 4 else np.array(q).reshape(4, 4)

    def design_lqr(self) -> Design:
        """K = R^-1 B^T P (numeric.lqr.lqr) on the linear model."""
        from numeric.lqr import lqr

        s = self.system
        plant = self.plant()
        v = self.controller_values(["Q", "R"])
        Q = self._q_matrix(v["Q"])
        try:
            res = lqr(plant.A, plant.B, Q, np.array([[v["R"]]]))
        except InputError as exc:
            self._field_error(f"{s}.controller.Q", str(exc))
            raise
        K = np.asarray(res.K, float).reshape(-1)
        nbar = self._tracking_gain(plant, K)
        d = Design("lqr", "LQR", s, K=K.tolist(), nbar=float(nbar), poles=list(res.poles),
                   notes=[f"Q = {v['Q']}, R = {v['R']:g}"])
        self.say(f"LQR: K = {_fmt_vec(K)}, closed-loop poles {fmt_poles(res.poles)}"
                 + (f", reference gain {nbar:.4g}" if self.tracking else ""))
        return self._store(d)

    def pid_gains(self) -> tuple[list, float | None]:
        v = self.controller_values(["Kp1", "Ki1", "Kd1", "Kp2", "Ki2", "Kd2", "N"])
        return [v[k] for k in ("Kp1", "Ki1", "Kd1", "Kp2", "Ki2", "Kd2")], v["N"]

    def set_pid(self, gains, origin: str) -> None:
        c = self.controller_params[self.system]
        self._setting_pid = True
        try:
            for name, g in zip(("Kp1", "Ki1", "Kd1", "Kp2", "Ki2", "Kd2"), gains, strict=True):
                setattr(c, name, f"{float(g):.6g}")
        finally:
            self._setting_pid = False
        self.pid_origin[self.system] = origin

    def pid_controller(self, gains, N, label):
        from numeric import pendulum_loop as pl

        if self.system == "CIPS":
            return pl.cips_two_loop_pid(gains, N, label)
        from numeric.rips import pid_pair

        return pl.from_rips_controller(pid_pair(gains, N=N, label=label))

    def design_pid(self) -> Design:
        """The PID of the gain fields: closed-loop poles on the linear model and, for the CIPS,
        the Routh/Krishnamurthi cart-mass range (Section 5.4)."""
        from numeric.pendulum_loop import closed_loop_matrix

        s = self.system
        gains, N = self.pid_gains()
        label = self.pid_origin.get(s) or "PID"
        ctrl = self.pid_controller(gains, N, label)
        poles = np.linalg.eigvals(closed_loop_matrix(self.plant(), ctrl))
        d = Design("pid", label, s, gains=list(gains), N=N, poles=list(poles))
        if max(p.real for p in poles) >= 0:
            self.say(f"{label}: the closed loop (linear model) is unstable: poles "
                     f"{fmt_poles(poles)}", "warning")
        else:
            self.say(f"{label}: closed-loop poles (linear model) {fmt_poles(poles)}")
        if s == "CIPS":
            d.extra["mass_range"] = self.update_mass_range(gains)
        return self._store(d)

    def update_mass_range(self, gains=None) -> dict:
        """The cart masses for which the two-loop PID keeps the CIPS stable
        (:func:`derive.cips_mass.mass_bound`, Section 5.4's approximated model, corrected):
        ``{"lower", "upper", "stable", "M", "text"}``; a warning when M is outside."""
        from derive.cips_mass import mass_bound

        if gains is None:
            gains, _ = self.pid_gains()
        v = self.system_values("CIPS")
        res = mass_bound(gains, model="approx",
                         params={k: v[k2] for k, k2 in (("m", "m"), ("l", "L"), ("J", "J"),
                                                        ("g", "g"), ("ka", "ka"))},
                         nominal=v["M"])
        j = res.to_json()
        lo, hi = j["Mc_lower"], j["Mc_upper"]
        if j["nominal_stable"]:
            text = (f"stable for {lo:.4g} < M < " if lo else "stable for 0 < M < ") + (
                f"{hi:.4g} kg" if hi is not None else "∞")
        else:
            ivs = [iv for iv in j["stable_intervals"] if iv[1] is None or iv[1] > 0]
            text = "stable for M in " + (", ".join(
                f"({max(a or 0, 0):.4g}, {'∞' if b is None else f'{b:.4g}'})" for a, b in ivs)
                if ivs else "no positive mass") + " kg"
        out = {"lower": lo, "upper": hi, "stable": bool(j["nominal_stable"]), "M": v["M"],
               "text": text, "gains": list(gains),
               "source": "Routh + Krishnamurthi (Section 5.4, approximated model, corrected)"}
        self.mass_range = out
        if not out["stable"]:
            self.say(f"cart mass M = {v['M']:g} kg is outside the range of this PID: {text}",
                     "warning")
        return out

    def design_qrawcp(self) -> Design:
        """CIPS: the QRAWCP-PID of 5.5.4 (corrected design): LQR on the reduced exact model
        (Q, R of the fields) via :func:`numeric.qrawcp.solve_simo`, the compensating pole from
        the s^4 coefficient with Kd1, Kd2 given, the 5 x 5 solve.  RIPS: the SIMO QRAWCP pair
        from the LQR poles with the pole at 6x the slowest (3.6.3,
        :func:`numeric.rips.simo_qrawcp`)."""
        s = self.system
        v = self.controller_values(["Q", "R"])
        Q = self._q_matrix(v["Q"])
        if not np.allclose(Q, np.diag(np.diag(Q))):
            raise InputError("QRAWCP takes a diagonal Q (4 numbers)")
        q = np.diag(Q)
        if s == "CIPS":
            from numeric import cips_qrawcp
            from numeric.cips import coefficients

            kd = self.controller_values(["qr_Kd1", "qr_Kd2"])
            c = coefficients(self.cips_params(), set="exact")
            p, lqr_poles = cips_qrawcp.lqr_quartic(c, kd["qr_Kd2"], q=q, r=v["R"])
            design = cips_qrawcp.corrected_design(c, p, kd["qr_Kd1"], kd["qr_Kd2"], q=q,
                                                  r=v["R"])
            L = -design["lam5"]
            gains = list(design["gains"])
            poles = list(np.roots(design["result"].achieved_poly))
            notes = [f"LQR poles {fmt_poles(lqr_poles)}", f"compensating pole {-L:.5g}",
                     "design model P1 = b1/s², P2 = b2/(s² - a2) (exact set, 5.5.4)"]
            if L <= 0:
                self.say(f"QRAWCP: the compensating pole {-L:.4g} is not in the left "
                         "half-plane for these Kd1, Kd2", "warning")
        else:
            from numeric.lqr import lqr
            from numeric.rips import GAIN_NAMES, linear_model, simo_qrawcp

            A, B, _, _ = linear_model(self.rips_params())
            res = lqr(A, B, np.diag(q), np.array([[v["R"]]]))
            slow = min(np.real(res.poles), key=abs)
            lam = RIPS_LAM_MULTIPLE * slow
            out = simo_qrawcp(res.poles, lam, self.rips_params())
            gains = [out["gains"][k] for k in GAIN_NAMES]
            poles = list(out["closed_loop_poles"])
            notes = [f"LQR poles {fmt_poles(res.poles)}", f"compensating pole {lam:.5g} "
                     "(6x the slowest, 3.6.3)", "minimum-norm gains (3.39)"]
        self.set_pid(gains, "QRAWCP-PID (5.5.4)" if s == "CIPS" else "QRAWCP-PID (3.6.3)")
        self.qrawcp_gains[s] = gains
        d = Design("qrawcp", self.pid_origin[s], s, gains=gains, poles=poles, notes=notes)
        self.say(f"{d.label}: gains {_fmt_vec(gains)}; design closed-loop poles "
                 f"{fmt_poles(poles)}")
        self._store(d)
        with self.action("PID"):
            self.design_pid()
        return d

    def kharitonov_bounds(self, delta: float) -> dict:
        """(5.79), (5.82), (5.112) at ``±delta`` of M, m, l, J about the current values:
        ``x1, y1`` (b1), ``x2, y2`` (b2) with the actuator gain, ``x3, y3`` (a3); each
        parameter occurrence bounded on its own (as printed)."""
        from numeric.cips_intervals import interval_bounds

        v = self.system_values("CIPS")
        try:
            return interval_bounds(v["M"], v["m"], v["L"], v["J"], v["g"], delta, ka=v["ka"])
        except ValueError:
            raise InputError("Kharitonov δ: the lower parameter bounds must stay positive "
                             "(δ < 100 %)") from None

    def design_sbl(self) -> Design:
        """The SBL/Kharitonov PID of 5.5.1: the gains (5.18), chosen in the thesis in the
        common stable region of the four Kharitonov SBL polynomials of each loop; checked here
        at the current parameters ±δ (Kharitonov's theorem on each loop's interval polynomial
        (5.74)/(5.77)) and on the true coupled loop (closed-loop poles, linear model)."""
        from derive.cips_mass import GAINS_SBL
        from numeric.kharitonov import IntervalPlant, loop_intervals, robustly_stable

        if self.system != "CIPS":
            raise InputError("the SBL/Kharitonov PID of Chapter 5 is for the CIPS")
        gains = [float(g) for g in GAINS_SBL]
        delta = self.controller_values(["kh_delta"])["kh_delta"] / 100.0
        b = self.kharitonov_bounds(delta)
        cart = IntervalPlant((b["x1"],), (b["y1"],), (0.0, 0.0, 1.0), (0.0, 0.0, 1.0))
        angle = IntervalPlant((b["x2"],), (b["y2"],), (-b["y3"], 0.0, 1.0),
                              (-b["x3"], 0.0, 1.0))
        verdict = {
            "cart": bool(robustly_stable(*loop_intervals(cart, *gains[:3]))),
            "angle": bool(robustly_stable(*loop_intervals(angle, *gains[3:]))),
        }
        self.set_pid(gains, "SBL-PID (5.18)")
        d = Design("sbl", "SBL-PID (5.18)", "CIPS", gains=gains,
                   notes=[f"Kharitonov ±{100 * delta:g} %: cart loop "
                          f"{'robustly stable' if verdict['cart'] else 'NOT robustly stable'}, "
                          f"angle loop "
                          f"{'robustly stable' if verdict['angle'] else 'NOT robustly stable'}"],
                   extra={"kharitonov": verdict, "bounds": b, "delta": delta})
        level = "info" if all(verdict.values()) else "warning"
        self.say(f"SBL-PID (5.18): {d.notes[0]} (each loop's four Kharitonov polynomials; "
                 "the loops are checked one at a time, as in 5.5.1)", level)
        self._store(d)
        with self.action("PID"):
            pid = self.design_pid()
            d.poles = pid.poles
        return d

    def preset_lqr_pid(self) -> None:
        from derive.cips_mass import GAINS_LQR

        if self.system != "CIPS":
            raise InputError("the LQR-PID of [1] is for the CIPS")
        self.set_pid([float(g) for g in GAINS_LQR], CANDIDATES[0])
        self.say("PID fields: the LQR-PID of [1] (5.17)")
        with self.action("PID"):
            self.design_pid()

    def candidate_gains(self, name: str) -> list:
        from derive.cips_mass import GAINS_LQR, GAINS_SBL

        if name == CANDIDATES[0]:
            return [float(g) for g in GAINS_LQR]
        if name == CANDIDATES[1]:
            return [float(g) for g in GAINS_SBL]
        if name == CANDIDATES[2]:
            if "CIPS" not in self.qrawcp_gains:
                raise InputError("design the QRAWCP-PID first (button 'QRAWCP-PID')")
            return list(self.qrawcp_gains["CIPS"])
        return self.pid_gains()[0]

    # -------------------------------------------------------------------------- runs
    def _grid(self, T: float, dt: float = 0.01) -> np.ndarray:
        if T > 120:
            raise InputError(f"run time must be at most 120 s, got {T:g}")
        n = max(2, int(round(T / dt)) + 1)
        return np.linspace(0.0, T, n)

    def run(self) -> Run | None:
        """Design the chosen controller from the current fields and simulate it; the run is
        appended to ``runs`` (at most ``MAX_RUNS``, oldest dropped)."""
        from numeric import pendulum_loop as pl

        s = self.system
        v = self.system_values()
        ctl = self.controller
        t = self._grid(v["T"])
        if ctl == "adaptive":
            return self._run_adaptive(v, t)
        plant = self.plant()
        if ctl in ("pole placement", "LQR"):
            d = self.design_pole_placement() if ctl == "pole placement" else self.design_lqr()
            controller = pl.state_feedback(d.K, d.nbar, d.label)
            label = d.label
        else:
            d = self.design_pid()
            label = d.label
            controller = self.pid_controller(d.gains, d.N, label)
        x0 = np.zeros(4)
        if s == "CIPS":
            x0[0], x0[2] = v["x0"], v["theta0"]
        else:
            x0[0], x0[1] = v["x0"], v["theta0"]
        lim = self.u_limit() if self.saturation else None
        res = pl.simulate(plant, controller, t, x0, v["ref"], model=self.model, u_limit=lim)
        run = self._append(label, ctl, t, res.X, res.u, res.u_demand, res.r, plant.params,
                           res.settings)
        self._report(run, res.saturated, res.diverged_at, lim)
        return run

    def _run_adaptive(self, v: dict, t: np.ndarray) -> Run:
        from numeric.adaptive import simulate_adaptive_cips_designs
        from numeric.simulate import PID

        if self.system != "CIPS":
            raise InputError("the adaptive policy of Chapter 5 is for the CIPS")
        alpha = self.controller_values(["alpha", "N"])
        N = alpha["N"]
        designs = []
        for name in (self.candidate1, self.candidate2):
            g = self.candidate_gains(name)
            designs.append((PID(*g[:3], N=N, derivative="measurement"),
                            PID(*g[3:], N=N, derivative="measurement")))
        if self.model == "nonlinear":
            self.say("adaptive policy: numeric.adaptive simulates it on the linear model only; "
                     "this run uses the linear model", "warning")
        if self.saturation:
            self.say("adaptive policy: numeric.adaptive has no actuator saturation; this run "
                     "is unsaturated", "warning")
        if v["ref"] != 0:
            self.say("adaptive policy: it regulates to x = 0 (5.5.2); the reference is not "
                     "used", "warning")
        dt = 1e-3  # one weight update per 1 ms sample (ERRATA)
        tf = np.linspace(0.0, t[-1], int(round(t[-1] / dt)) + 1)
        p = self.cips_params()
        res = simulate_adaptive_cips_designs(designs, tf, params=p, model="linearised",
                                             theta0=v["theta0"], x0=v["x0"],
                                             alpha=alpha["alpha"], policy=self.policy)
        step = max(1, int(round((t[1] - t[0]) / dt)))
        y = res.y[0][:, ::step]
        X = np.column_stack([y[0], np.gradient(y[0], tf[::step]), y[1],
                             np.gradient(y[1], tf[::step])])
        u = np.asarray(res.p[0]).reshape(-1)[::step]
        w = np.asarray(res.w[0])[:, ::step]
        label = f"adaptive ({self.candidate1.split(' ')[0]} + {self.candidate2.split(' ')[0]})"
        settings = {"model": "linear (numeric.adaptive, 'linearised', no friction)",
                    "alpha": alpha["alpha"], "policy": self.policy, "dt": dt,
                    "candidates": [self.candidate1, self.candidate2],
                    "velocities": "numerical derivative of the sampled outputs (display only)"}
        run = self._append(label, "adaptive", tf[::step], X, u, u, np.zeros_like(u),
                           p.as_dict(), settings, weights=w, model="linear")
        div = int(np.ravel(res.diverged_at)[0])
        self._report(run, 0.0, None if div < 0 else float(tf[div]), None)
        return run

    def _append(self, label, ctl, t, X, u, ud, r, params, settings, weights=None,
                model=None) -> Run:
        model = model or self.model
        used = {r_.color for r_ in self.runs}
        color = next((c for c in PALETTE if c not in used), PALETTE[self._next_id % 10])
        run = Run(self._next_id, f"#{self._next_id} {label} ({model})", self.system, ctl,
                  model, np.asarray(t, float), np.asarray(X, float), np.asarray(u, float),
                  np.asarray(ud, float), np.asarray(r, float), color, dict(params), settings,
                  weights)
        self._next_id += 1
        mine = [r_ for r_ in self.runs if r_.system == self.system]
        others = [r_ for r_ in self.runs if r_.system != self.system]
        self.runs = others + [*mine, run][-MAX_RUNS:]
        return run

    def _report(self, run: Run, saturated: float, diverged, lim) -> None:
        ang = run.angle
        fin = np.isfinite(ang)
        fell = bool(np.any(np.abs(ang[fin]) > math.pi / 2)) if fin.any() else True
        parts = [f"{run.label}: simulated {run.t[-1]:g} s"]
        if diverged is not None:
            parts.append(f"diverged at t = {float(diverged):.3g} s")
        if fell:
            parts.append("the pendulum fell (|angle| > π/2)")
        else:
            parts.append(f"max |angle| {np.nanmax(np.abs(ang)):.3g} rad")
        if lim is not None and saturated > 0:
            parts.append(f"the actuator was at its limit ±{lim:.3g} for "
                         f"{100 * saturated:.1f} % of the run")
        if run.system == "CIPS" and fin.any() and np.nanmax(np.abs(run.position)) > RAIL:
            parts.append(f"the cart leaves the rail ±{RAIL} m (5.4.1)")
        level = "warning" if (fell or diverged is not None) else "info"
        self.say("; ".join(parts), level)
        if fell and lim is not None and saturated > 0.2:
            self.say("suggestion: the controller saturates; raise the force/voltage limit "
                     "under 'more', switch saturation off, or choose a gentler design",
                     "info")

    def clear_runs(self) -> None:
        self.runs = []
        self.say("runs cleared")

    # ------------------------------------------------------------------------ outputs
    def run_csv(self, run: Run) -> str:
        buf = io.StringIO()
        cols = run.columns()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(list(cols))
        for row in zip(*cols.values(), strict=True):
            w.writerow([f"{float(v):.10g}" for v in row])
        return buf.getvalue()

    def session(self) -> dict:
        return {
            "format": SESSION_FORMAT, "version": SESSION_VERSION, "system": self.system,
            "controller": self.controller, "model": self.model,
            "saturation": self.saturation, "tracking": self.tracking,
            "candidates": [self.candidate1, self.candidate2], "policy": self.policy,
            "parameters": {s: {f.name: getattr(self.system_params[s], f.name)
                               for f in self.fields[s]} for s in SYSTEMS},
            "controllers": {s: {f.name: getattr(self.controller_params[s], f.name)
                                for f in self.controller_fields[s]} for s in SYSTEMS},
            "pid_origin": dict(self.pid_origin),
            "qrawcp_gains": {k: list(v) for k, v in self.qrawcp_gains.items()},
            "designs": {k: d.to_json() for k, d in self.designs.items()},
            "runs": [r.to_json() for r in self.runs],
        }

    def session_json(self) -> str:
        from reports.strict_json import dumps

        return dumps(self.session(), indent=1)

    def load_session(self, text: str | bytes) -> None:
        """Restore a session saved by :meth:`session_json` (fields, designs, runs)."""
        try:
            d = json.loads(text)
        except (ValueError, UnicodeDecodeError) as exc:
            raise InputError(f"the file is not JSON ({' '.join(str(exc).split())})") from None
        if not isinstance(d, dict) or d.get("format") != SESSION_FORMAT:
            raise InputError("the file is not a pidkit GUI session")
        if d.get("version") != SESSION_VERSION:
            raise InputError(f"unsupported session version {d.get('version')!r}")
        try:
            if d["system"] not in SYSTEMS:
                raise InputError(f"unknown system {d['system']!r}")
            runs = [Run.from_json(r) for r in d.get("runs", [])]
            designs = {k: Design.from_json(v) for k, v in d.get("designs", {}).items()}
            for s in SYSTEMS:
                for f in self.fields[s]:
                    if f.name in d["parameters"].get(s, {}):
                        setattr(self.system_params[s], f.name,
                                str(d["parameters"][s][f.name]))
                for f in self.controller_fields[s]:
                    if f.name in d["controllers"].get(s, {}):
                        setattr(self.controller_params[s], f.name,
                                str(d["controllers"][s][f.name]))
        except (KeyError, TypeError, AttributeError) as exc:
            raise InputError(f"the session file lacks or mangles {exc}") from None
        self.field_errors = {}
        self.system = d["system"]
        for name in ("controller", "model", "policy"):
            if d.get(name) in self.param[name].objects:
                setattr(self, name, d[name])
        self.saturation = bool(d.get("saturation", True))
        self.tracking = bool(d.get("tracking", True))
        c1, c2 = (d.get("candidates") or CANDIDATES[:2])[:2]
        if c1 in CANDIDATES and c2 in CANDIDATES:
            self.candidate1, self.candidate2 = c1, c2
        self.pid_origin.update({k: str(v) for k, v in d.get("pid_origin", {}).items()})
        self.qrawcp_gains = {k: [float(x) for x in v]
                             for k, v in d.get("qrawcp_gains", {}).items()}
        self.designs = designs
        self._next_id = max([r.id for r in runs], default=0) + 1
        self.runs = runs
        self.say(f"session loaded: {len(runs)} run(s), {len(designs)} design(s)")

    # --------------------------------------------------------------------- geometry
    def geometry(self, run: Run, k: int) -> dict:
        """The drawing of the pendulum at sample ``k`` of ``run``, to scale (metres):
        ``{"patches": {"xs", "ys"}, "lines": {"xs", "ys"}, "points": {"x", "y", "size"}}``."""
        p = run.params
        X = run.X[min(max(k, 0), len(run.t) - 1)]
        if not np.all(np.isfinite(X)):
            X = np.zeros(4)
        if run.system == "CIPS":
            return cips_drawing(X[0], X[2], p["l"], p["m"])
        return rips_drawing(X[0], X[1], p["Lr"], p["Lp"])

    def system_info(self) -> dict:
        """The *System* view: the state-space model and the transfer functions, symbolic
        (:mod:`derive.models`) and at the current numbers, and the free-body diagram."""
        s = self.system
        info = {"system": s}
        if s == "CIPS":
            info.update(_cips_info(self.cips_params()))
        else:
            info.update(_rips_info(self.rips_params()))
        self.info_version += 1
        return info


def warm_up() -> None:
    """Build the symbolic models and generated code once (in the background at server start),
    so that the first clicks answer at once.  Plain calls, no :meth:`GuiModel.action`: that
    guard changes the process-wide warning filters, which another thread must not do."""
    m = GuiModel()
    m.design_lqr()
    m.update_mass_range()
    m.system_info()
    m.system = "RIPS"
    m.design_lqr()
    m.system_info()
