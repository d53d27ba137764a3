"""Drawings and the *System* view of the Section 5.6 GUI: the pendulums to scale (animation
frames), the free-body diagram drawn from the parameters, and the state-space models and
transfer functions as LaTeX (symbolic from :mod:`derive.models`, numeric from :mod:`numeric`)."""

from __future__ import annotations

import math

import numpy as np

from gui.records import CART_H, CART_W, fmt_poles


# ------------------------------------------------------------------------------ drawing
def cips_drawing(x: float, theta: float, l: float, m: float) -> dict:
    """Cart (nominal 0.3 m x 0.12 m), pendulum rod to its centre of mass at ``l`` (the bob),
    the thesis's angle (``theta > 0`` leans towards -x: it is the negative of Appendix A's)."""
    w, h = CART_W, CART_H
    px, py = x, h + 0.04
    gx, gy = px - l * math.sin(theta), py + l * math.cos(theta)
    bob = 10 + 30 * (m / 0.23) ** (1 / 3) if m > 0 else 10
    return {
        "patches": {"xs": [[x - w / 2, x + w / 2, x + w / 2, x - w / 2]],
                    "ys": [[0.04, 0.04, 0.04 + h, 0.04 + h]]},
        "lines": {"xs": [[px, gx]], "ys": [[py, gy]]},
        "points": {"x": [x - w / 3, x + w / 3, px, gx], "y": [0.02, 0.02, py, gy],
                   "size": [12, 12, 8, bob]},
    }


def _rips_project(X, Y, Z):
    return Y - 0.45 * X, Z - 0.25 * X


def rips_drawing(theta: float, alpha: float, Lr: float, Lp: float) -> dict:
    """Motor, rotary arm and pendulum in an oblique projection (3D positions of Fig. B.1: tip
    ``P = Lr (cos θ, sin θ, 0)``, pendulum ``P + Lp (σ sin α e_t + cos α e_z)``, σ = -1 as
    :data:`derive.models.rips.MODEL`)."""
    from derive.models.rips import MODEL

    sg = MODEL[1]
    P = (Lr * math.cos(theta), Lr * math.sin(theta), 0.0)
    et = (-math.sin(theta), math.cos(theta), 0.0)
    E = tuple(P[i] + Lp * (sg * math.sin(alpha) * et[i] + (math.cos(alpha) if i == 2 else 0.0))
              for i in range(3))
    p0 = _rips_project(0.0, 0.0, 0.0)
    p1 = _rips_project(*P)
    p2 = _rips_project(*E)
    ring = [_rips_project(Lr * math.cos(a), Lr * math.sin(a), 0.0)
            for a in np.linspace(0, 2 * math.pi, 49)]
    bw = 0.35 * Lr
    return {
        "patches": {"xs": [[-bw, bw, bw, -bw]], "ys": [[-1.4 * Lr, -1.4 * Lr, -0.02, -0.02]]},
        "lines": {"xs": [[q[0] for q in ring], [p0[0], p1[0]], [p1[0], p2[0]]],
                  "ys": [[q[1] for q in ring], [p0[1], p1[1]], [p1[1], p2[1]]]},
        "points": {"x": [p0[0], p1[0], p2[0]], "y": [p0[1], p1[1], p2[1]],
                   "size": [10, 8, 8]},
    }


def free_body(system: str, params: dict) -> dict:
    """The free-body diagram drawn from the parameters: shapes as :func:`cips_drawing` /
    :func:`rips_drawing` at an illustrative angle, and the forces as arrows
    ``{"x0", "y0", "x1", "y1", "label"}`` with their values."""
    if system == "CIPS":
        l, m, Mc, g, b = params["l"], params["m"], params["Mc"], params["g"], params["b"]
        th = 0.35
        d = cips_drawing(0.0, th, l, m)
        px, py = 0.0, CART_H + 0.04
        gx, gy = px - l * math.sin(th), py + l * math.cos(th)
        s = 0.25
        arrows = [
            (-0.45, 0.10, -CART_W / 2, 0.10, "F = ka u"),
            (CART_W / 2 + 0.25, 0.07, CART_W / 2, 0.07, f"b ẋ (b = {b:g})"),
            (0.05, 0.04, 0.05, 0.04 - s, f"M g = {Mc * g:.3g} N"),
            (gx, gy, gx, gy - s, f"m g = {m * g:.3g} N"),
            (px, py, px + 0.2, py, "λ (pivot, horizontal)"),
            (px, py, px, py + 0.2, "γ (pivot, vertical)"),
            (-0.05, -0.2, -0.05, 0.0, "normal force"),
        ]
        labels = [(gx - 0.05, gy + 0.06, f"centre of mass, l = {l:g} m"),
                  (px + 0.02, py + 0.28, f"θ = {th} rad (thesis sign)")]
    else:
        Lr, Lp, Mp, g = params["Lr"], params["Lp"], params["Mp"], params["g"]
        th, al = 0.5, 0.4
        d = rips_drawing(th, al, Lr, Lp)
        p1 = _rips_project(Lr * math.cos(th), Lr * math.sin(th), 0.0)
        c = rips_drawing(th, al, Lr, Lp / 2)["points"]
        gx, gy = c["x"][2], c["y"][2]
        arrows = [(p1[0], p1[1], p1[0], p1[1] + 0.5 * Lp, "pivot force"),
                  (gx, gy, gx, gy - 0.6 * Lp, f"Mp g = {Mp * g:.3g} N"),
                  (0.0, -0.02, 0.6 * Lr, -0.02, "τ = kt (V - km θ̇)/Rm")]
        labels = [(gx + 0.01, gy, f"Lp = {Lp:g} m"), (p1[0], p1[1] - 0.03, f"Lr = {Lr:g} m")]
    return {"drawing": d,
            "arrows": {k: [a[i] for a in arrows] for i, k in
                       enumerate(("x0", "y0", "x1", "y1", "label"))},
            "labels": {k: [a[i] for a in labels] for i, k in enumerate(("x", "y", "text"))}}


# ------------------------------------------------------------------------ System view
def _latex_number(v: float, d: int = 4) -> str:
    if v == 0:
        return "0"
    s = f"{v:.{d}g}"
    if "e" in s:
        mant, ex = s.split("e")
        return rf"{mant} \times 10^{{{int(ex)}}}"
    return s


def _latex_matrix(M) -> str:
    M = np.atleast_2d(np.asarray(M, float))
    rows = [" & ".join(_latex_number(float(v)) for v in row) for row in M]
    return r"\begin{bmatrix}" + r"\\".join(rows) + r"\end{bmatrix}"


def _latex_poly(c, var: str = "s") -> str:
    c = np.trim_zeros(np.asarray(c, float), "f")
    n = len(c) - 1
    terms = []
    for k, a in enumerate(c):
        p = n - k
        if abs(a) < 1e-14 * max(1.0, float(np.max(np.abs(c)))):
            continue
        mag = abs(a)
        coef = "" if (abs(mag - 1) < 1e-12 and p > 0) else _latex_number(mag)
        mono = "" if p == 0 else (var if p == 1 else f"{var}^{{{p}}}")
        sign = "-" if a < 0 else "+"
        terms.append((sign, f"{coef}{mono}"))
    if not terms:
        return "0"
    out = ("-" if terms[0][0] == "-" else "") + terms[0][1]
    for sign, t in terms[1:]:
        out += f" {sign} {t}"
    return out


def _latex_tf(num, den) -> str:
    return rf"\dfrac{{{_latex_poly(num)}}}{{{_latex_poly(den)}}}"


def _cips_info(p) -> dict:
    import sympy

    from derive.models import cips as dc
    from numeric import cips as nc

    S = dc.symbols()
    A, B, _ = dc.state_space("exact", dc.THESIS, True, "u")
    psi = sympy.Symbol(r"\psi")
    psi_expr = sympy.expand(S.J * (S.Mc + S.m) + S.Mc * S.m * S.l**2)

    def short(e):
        return sympy.simplify(e).subs(psi_expr, psi)

    As, Bs = A.applyfunc(short), B.applyfunc(short)
    tf = dc.transfer_functions("exact", dc.THESIS, False, "u")
    An, Bn, _ = nc.linear_model(p, set="exact", model="linearised", damping=True)
    Px, Pth = nc.transfer_functions(p, set="exact", model="linearised", damping=False)
    sym = (r"\dot X = A X + B u,\quad X = (x, \dot x, \theta, \dot\theta)^T,\quad "
           r"F = k_a u,\quad \psi = J (M_c + m) + M_c m l^2")
    return {
        "state_space_symbolic": sym + r"\\ A = " + sympy.latex(As) + r",\quad B = "
        + sympy.latex(Bs),
        "state_space_numeric": r"A = " + _latex_matrix(An) + r",\quad B = " + _latex_matrix(Bn),
        "tf_symbolic": r"\frac{x(s)}{U(s)} = " + sympy.latex(tf.x) + r",\qquad"
        r"\frac{\theta(s)}{U(s)} = " + sympy.latex(tf.theta),
        "tf_numeric": r"\frac{x(s)}{U(s)} = " + _latex_tf(Px.num[0][0], Px.den[0][0])
        + r",\qquad \frac{\theta(s)}{U(s)} = " + _latex_tf(Pth.num[0][0], Pth.den[0][0]),
        "notes": ("Lagrange model of Appendix A (derive.models.cips), linearised about the "
                  "upright position; the thesis's angle (the negative of Appendix A's). The "
                  "state space includes the friction b, d; the transfer functions are those of "
                  "(5.5)-(5.6) (b = d = 0). The simulation's linear model is the numeric A, B."),
        "fbd": free_body("CIPS", p.as_dict()),
        "open_loop_poles": fmt_poles(np.linalg.eigvals(An)),
    }


def _rips_info(p: dict) -> dict:
    import sympy

    from derive.models import rips as dr
    from numeric import rips as nr

    A, B, _, _ = dr.state_space("corrected", False)
    An, Bn, _, _ = nr.linear_model(p)
    tfn = nr.transfer_functions(p)
    c = dr.tf_coefficients("corrected")
    return {
        "state_space_symbolic": r"\dot X = A X + B V_m,\quad X = (\theta, \alpha, \dot\theta, "
        r"\dot\alpha)^T\\ A = " + sympy.latex(A) + r",\quad B = " + sympy.latex(B),
        "state_space_numeric": r"A = " + _latex_matrix(An) + r",\quad B = " + _latex_matrix(Bn),
        "tf_symbolic": r"\frac{\theta(s)}{V_m(s)} = \frac{b_1 s^2 + b_2}{s^4 + d_1 s^3 + d_2 s^2"
        r" + d_3 s},\ \frac{\alpha(s)}{V_m(s)} = \frac{a_1 s^2}{s^4 + d_1 s^3 + d_2 s^2 + d_3 s}"
        r",\\ b_1 = " + sympy.latex(c["b1"]) + r",\ a_1 = " + sympy.latex(c["a1"]),
        "tf_numeric": r"\frac{\theta(s)}{V_m(s)} = " + _latex_tf(*tfn["theta"])
        + r",\qquad \frac{\alpha(s)}{V_m(s)} = " + _latex_tf(*tfn["alpha"]),
        "notes": ("Euler-Lagrange model (B.1)-(B.3) (derive.models.rips), linearised about the "
                  "upright pendulum; (3.146)/(3.145) corrected (ERRATA); with the damping "
                  "Dr, Dp in the numbers."),
        "fbd": free_body("RIPS", p),
        "open_loop_poles": fmt_poles(np.linalg.eigvals(An)),
    }
