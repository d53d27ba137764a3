"""Inputs, records and parsing of the Section 5.6 GUI (:mod:`gui.model` uses them): the text
fields of the parameter and controller panels (defaults from Table 5.1 / Table B.1 where the
models define them), the design and run records with their JSON form, and the parsers of
numbers, vectors and poles (every number through :func:`derive.parse.parse_number`)."""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass, field

import numpy as np
import param

from derive.errors import InputError

SYSTEMS = ("CIPS", "RIPS")
CONTROLLERS = ("pole placement", "LQR", "PID", "adaptive")
MODELS = ("linear", "nonlinear")
SESSION_FORMAT = "pidkit-gui-session"
SESSION_VERSION = 1
PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2",
           "#17becf", "#7f7f7f", "#bcbd22")
MAX_RUNS = 10
#: CIPS drawing: Table 5.1 gives no cart size; a nominal 0.3 m x 0.12 m body.
CART_W, CART_H = 0.3, 0.12
#: 5.4.1: cart rail +-0.5 m, |theta| < 0.2 rad.
RAIL = 0.5
#: RIPS voltage limit: the +-10 V of the QUBE/RIPS cases of Section 3.6 (ch3 studies).
RIPS_V_MAX = 10.0
#: RIPS QRAWCP pole rule of 3.6.3: the compensating pole at 6x the real part of the slowest
#: target pole.
RIPS_LAM_MULTIPLE = 6.0


# ----------------------------------------------------------------------------- fields
@dataclass(frozen=True)
class Field:
    name: str
    label: str
    default: str
    unit: str
    doc: str
    check: str = "positive"  # positive | nonneg | any | positive_or_blank
    group: str = "main"  # main | more | run


def _cips_fields() -> tuple:
    from numeric.cips import TABLE_5_1, Params

    p = Params()
    return (
        Field("M", "cart mass M", f"{p.Mc:g}", "kg", "M_c, Table 5.1"),
        Field("m", "pendulum mass m", f"{p.m:g}", "kg", "Table 5.1"),
        Field("L", "length l", f"{p.l:g}", "m", "pivot to centre of mass, Table 5.1"),
        Field("J", "inertia J", f"{p.J:g}", "kg m²", "about the centre of mass, Table 5.1"),
        Field("g", "gravity g", f"{p.g:g}", "m/s²", "9.81 (ERRATA; Table 5.1 prints 9.8)",
              group="more"),
        Field("b", "cart friction b", f"{p.b:g}", "N s/m", "Table 5.1", "nonneg", "more"),
        Field("d", "pivot damping d", f"{p.d:g}", "N m s", "Table 5.1", "nonneg", "more"),
        Field("ka", "actuator gain ka", f"{p.ka:g}", "N/V", "F = ka u (5.5.2.3, [1])",
              group="more"),
        Field("F_max", "force limit F_max", f"{TABLE_5_1['F_max']:g}", "N",
              "actuator saturation |F| <= F_max (Table 5.1, (5.56))", group="more"),
        Field("theta0", "θ(0)", "0.1", "rad", "initial pendulum angle (5.5.1.5)", "any", "run"),
        Field("x0", "x(0)", "0", "m", "initial cart position", "any", "run"),
        Field("ref", "reference x", "0", "m", "reference cart position", "any", "run"),
        Field("T", "run time", "10", "s", "simulation horizon", "positive", "run"),
    )


def _rips_fields() -> tuple:
    from numeric.rips import table_b_1

    p = table_b_1()
    return (
        Field("Mr", "arm mass Mr", f"{p['Mr']:g}", "kg", "Table B.1"),
        Field("Mp", "pendulum mass Mp", f"{p['Mp']:g}", "kg", "Table B.1"),
        Field("Lp", "pendulum length Lp", f"{p['Lp']:g}", "m", "Table B.1"),
        Field("Jp", "inertia Jp", "", "kg m²", "blank: Mp Lp²/12 (Table B.1)",
              "positive_or_blank"),
        Field("Lr", "arm length Lr", f"{p['Lr']:g}", "m", "Table B.1", group="more"),
        Field("Jr", "arm inertia Jr", "", "kg m²", "blank: Mr Lr²/12 (Table B.1)",
              "positive_or_blank", "more"),
        Field("Rm", "resistance Rm", f"{p['Rm']:g}", "Ω", "Table B.1", group="more"),
        Field("kt", "torque constant kt", f"{p['kt']:g}", "N m/A", "Table B.1", group="more"),
        Field("km", "back-emf constant km", f"{p['km']:g}", "V s/rad", "Table B.1",
              group="more"),
        Field("Dr", "arm damping Dr", f"{p['Dr']:g}", "N m s", "not given: 0 (ERRATA)",
              "nonneg", "more"),
        Field("Dp", "pendulum damping Dp", f"{p['Dp']:g}", "N m s", "not given: 0 (ERRATA)",
              "nonneg", "more"),
        Field("g", "gravity g", f"{p['g']:g}", "m/s²", "9.81", group="more"),
        Field("V_max", "voltage limit V_max", f"{RIPS_V_MAX:g}", "V",
              "actuator saturation |V| <= V_max (Section 3.6)", group="more"),
        Field("theta0", "α(0)", "0.1", "rad", "initial pendulum angle", "any", "run"),
        Field("x0", "θ(0)", "0", "rad", "initial arm angle", "any", "run"),
        Field("ref", "reference θ", "0", "rad", "reference arm angle", "any", "run"),
        Field("T", "run time", "10", "s", "simulation horizon", "positive", "run"),
    )


def _controller_fields(system: str) -> tuple:
    from derive.cips_mass import GAINS_LQR

    if system == "CIPS":
        gains = GAINS_LQR
        names = ("Kp1", "Ki1", "Kd1", "Kp2", "Ki2", "Kd2")
        docs = ("cart loop C1", "cart loop C1", "cart loop C1", "angle loop C2", "angle loop C2",
                "angle loop C2")
        extra = (
            Field("qr_Kd1", "QRAWCP Kd1", GAINS_LQR[2], "", "(5.178): as in [1]", "any"),
            Field("qr_Kd2", "QRAWCP Kd2", GAINS_LQR[5], "", "(5.178): as in [1]", "any"),
            Field("kh_delta", "Kharitonov δ", "20", "%", "±δ of M, m, l, J (Table 5.5)",
                  "nonneg"),
        )
        N = "100"
    else:
        gains = ("0", "0", "0", "0", "0", "0")
        names = ("Kp1", "Ki1", "Kd1", "Kp2", "Ki2", "Kd2")
        docs = ("arm loop C1", "arm loop C1", "arm loop C1", "pendulum loop C2",
                "pendulum loop C2", "pendulum loop C2")
        extra = ()
        N = "100"
    return (
        Field("poles", "desired poles", "-2, -3, -4, -5", "", "four closed-loop poles "
              "(a+bj in conjugate pairs)", "any"),
        Field("Q", "Q", "1, 1, 1, 1", "", "diagonal of Q (4 numbers) or all 16 entries", "any"),
        Field("R", "R", "1", "", "R > 0", "positive"),
        *(Field(n, n, g, "", d, "any") for n, g, d in zip(names, gains, docs, strict=True)),
        Field("N", "derivative filter N", N, "rad/s",
              "Kd N s/(s+N); blank: ideal derivative" if system == "CIPS"
              else "Kd N s/(s+N)", "positive_or_blank" if system == "CIPS" else "positive"),
        *extra,
        Field("alpha", "adaptation rate α", "1", "", "ERRATA: α = 1", "nonneg"),
    )


def _parameterized(name: str, fields: tuple, extra: dict | None = None):
    attrs = {f.name: param.String(default=f.default, label=f.label, doc=f.doc) for f in fields}
    attrs.update(extra or {})
    return type(name, (param.Parameterized,), attrs)


#: The PID gain sets the adaptive policy can take as candidates.
CANDIDATES = ("LQR-PID [1] (5.17)", "SBL-PID (5.18)", "QRAWCP-PID (5.5.4)", "PID fields")


# ------------------------------------------------------------------------------ records
@dataclass
class Message:
    level: str  # info | warning | error
    text: str
    when: float = field(default_factory=time.time)


@dataclass
class Design:
    kind: str
    label: str
    system: str
    K: list | None = None
    nbar: float | None = None
    gains: list | None = None
    N: float | None = None
    poles: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    extra: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        return {"kind": self.kind, "label": self.label, "system": self.system, "K": self.K,
                "nbar": self.nbar, "gains": self.gains, "N": self.N,
                "poles": [[p.real, p.imag] for p in self.poles], "notes": list(self.notes),
                "extra": _jsonable(self.extra)}

    @classmethod
    def from_json(cls, d: dict) -> Design:
        return cls(kind=str(d["kind"]), label=str(d["label"]), system=str(d["system"]),
                   K=d.get("K"), nbar=d.get("nbar"), gains=d.get("gains"), N=d.get("N"),
                   poles=[complex(a, b) for a, b in d.get("poles", [])],
                   notes=list(d.get("notes", [])), extra=dict(d.get("extra", {})))


@dataclass
class Run:
    id: int
    label: str
    system: str
    controller: str
    model: str
    t: np.ndarray
    X: np.ndarray  # [nt, 4]
    u: np.ndarray
    u_demand: np.ndarray
    r: np.ndarray
    color: str
    params: dict
    settings: dict = field(default_factory=dict)
    weights: np.ndarray | None = None  # adaptive [2, nt]

    @property
    def position(self) -> np.ndarray:  # cart position x / arm angle theta
        return self.X[:, 0]

    @property
    def angle(self) -> np.ndarray:  # pendulum angle theta / alpha
        return self.X[:, 2] if self.system == "CIPS" else self.X[:, 1]

    def columns(self) -> dict:
        names = _STATE_NAMES[self.system]
        out = {"t": self.t}
        for k, n in enumerate(names):
            out[n] = self.X[:, k]
        out["u"] = self.u
        out["u_demand"] = self.u_demand
        out["reference"] = self.r
        if self.weights is not None:
            out["w1"], out["w2"] = self.weights[0], self.weights[1]
        return out

    def to_json(self) -> dict:
        return {"id": self.id, "label": self.label, "system": self.system,
                "controller": self.controller, "model": self.model, "color": self.color,
                "params": _jsonable(self.params), "settings": _jsonable(self.settings),
                "signals": {k: _floats(v) for k, v in self.columns().items()}}

    @classmethod
    def from_json(cls, d: dict) -> Run:
        sysname = str(d["system"])
        if sysname not in SYSTEMS:
            raise InputError(f"a run has an unknown system {sysname!r}")
        sig = d["signals"]
        names = _STATE_NAMES[sysname]
        t = _array(sig["t"], "t")
        X = np.column_stack([_array(sig[n], n) for n in names])
        w = None
        if "w1" in sig:
            w = np.vstack([_array(sig["w1"], "w1"), _array(sig["w2"], "w2")])
        arrays = [X[:, k] for k in range(4)] + [_array(sig["u"], "u")]
        if any(a.shape != t.shape for a in arrays):
            raise InputError("a run's signals have different lengths")
        return cls(id=int(d["id"]), label=str(d["label"]), system=sysname,
                   controller=str(d["controller"]), model=str(d["model"]), t=t, X=X,
                   u=_array(sig["u"], "u"), u_demand=_array(sig.get("u_demand", sig["u"]), "u"),
                   r=_array(sig.get("reference", [0.0] * t.size), "reference"),
                   color=str(d.get("color", PALETTE[0])), params=dict(d.get("params", {})),
                   settings=dict(d.get("settings", {})), weights=w)


_STATE_NAMES = {"CIPS": ("x", "xdot", "theta", "thetadot"),
                "RIPS": ("theta", "alpha", "thetadot", "alphadot")}


def _floats(a) -> list:
    return [None if not math.isfinite(v) else float(v) for v in np.asarray(a, float).ravel()]


def _array(v, what) -> np.ndarray:
    try:
        a = np.array([np.nan if x is None else float(x) for x in v], float)
    except (TypeError, ValueError):
        raise InputError(f"the session's signal {what!r} is not a list of numbers") from None
    return a


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, complex):
        return [x.real, x.imag]
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(float(x)) else str(float(x))
    if isinstance(x, np.integer):
        return int(x)
    if x is None or isinstance(x, (bool, int, str)):
        return x
    return str(x)


# ------------------------------------------------------------------------------ parsing
def number(text: str, what: str) -> float:
    """One finite number through the project's parser (:func:`derive.parse.parse_number`)."""
    from derive.parse import parse_number

    return float(parse_number(str(text), what=what))


def vector(text: str, what: str, sizes: tuple) -> list[float]:
    from derive.parse import parse_vector

    v = [float(x) for x in parse_vector(str(text), min_len=1, max_len=64, what=what)]
    if len(v) not in sizes:
        raise InputError(f"{what}: expected {' or '.join(map(str, sizes))} numbers, "
                         f"got {len(v)}")
    return v


_IMAG = re.compile(r"^(?P<re>.*?)(?P<sign>[+-])\s*(?P<im>[^+-]*)[ij]$")


def parse_poles(text: str, what: str = "poles") -> list[complex]:
    """Four closed-loop poles: ``"-2, -3, -4+1j, -4-1j"`` (commas or semicolons between the
    poles; complex ones as ``a+bj`` / ``a-bj`` in conjugate pairs).  Each real and imaginary
    part goes through :func:`derive.parse.parse_number`."""
    text = str(text).strip()
    if not text:
        raise InputError(f"{what} is empty")
    items = [s.strip() for s in re.split(r"[,;]", text)] if re.search(r"[,;]", text) \
        else text.split()
    out = []
    for item in items:
        if not item:
            raise InputError(f"{what}: an empty entry")
        body = item.replace(" ", "")
        if body.endswith(("j", "i")):
            m = _IMAG.match(body)
            if m and m.group("re") not in ("", "+", "-"):
                re_part = number(m.group("re"), what)
                im_text = m.group("im") or "1"
                im = number(im_text, what) * (-1.0 if m.group("sign") == "-" else 1.0)
            else:  # a pure imaginary number
                re_part = 0.0
                im = number(body[:-1] if body[:-1] not in ("", "+", "-") else body[:-1] + "1",
                            what)
            out.append(complex(re_part, im))
        else:
            out.append(complex(number(item, what), 0.0))
    if len(out) != 4:
        raise InputError(f"{what}: the system has order 4, give 4 poles (got {len(out)})")
    for p in out:
        if abs(p.imag) > 0 and not any(abs(q - p.conjugate()) < 1e-12 * max(1, abs(p))
                                       for q in out):
            raise InputError(f"{what}: the complex pole {_fmt_c(p)} needs its conjugate")
    if len({(round(p.real, 12), round(p.imag, 12)) for p in out}) < 4:
        raise InputError(f"{what}: give four distinct poles (a single-input pole placement "
                         "cannot place a repeated pole here)")
    return out


def _fmt_c(z: complex, d: int = 4) -> str:
    if abs(z.imag) < 1e-12:
        return f"{z.real:.{d}g}"
    return f"{z.real:.{d}g}{'+' if z.imag >= 0 else '-'}{abs(z.imag):.{d}g}j"


def fmt_poles(poles) -> str:
    z = sorted((complex(p) for p in poles), key=lambda v: (v.real, -v.imag))
    return ", ".join(_fmt_c(v) for v in z)


def _fmt_vec(v) -> str:
    return "[" + ", ".join(f"{float(x):.5g}" for x in np.ravel(v)) + "]"
