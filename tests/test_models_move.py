"""The CIPS and RIPS generated model functions live in numeric/models/ (issue 16 item 2): one
source per model, each argument documented, and the code that runs unchanged by the move.

Bit-identity.  The move may change the generated *docstring* only (``arg_docs``).  Each
generator of :mod:`numeric.models.cips` / :mod:`numeric.models.rips` is checked against the
recipe it replaced (the call of :func:`derive.codegen.generate_source` that
``numeric/cips.py``, ``numeric/rips.py`` and ``numeric/pendulum_loop.py`` made before the move,
written out below): the function bodies after the docstring are the same code (compared as
ASTs), the arguments the same in the same order (the one exception is recorded: the RIPS
scalar accelerations of the single loop lost the arm angle theta, which no formula uses), and
the cse flag and backend are the recipe's.  The same code on the same inputs gives the same
floats; the numbers were also compared bitwise before and after the move on thesis cases
(476 arrays, 55306 numbers of numeric.cips, numeric.rips and numeric.pendulum_loop: all
identical; the lead's record of the move).
"""

from __future__ import annotations

import ast
import inspect
import re
from pathlib import Path

import numpy as np
import pytest

from derive import codegen
from derive.models import cips as dcips
from derive.models import rips as drips
from numeric import cips, pendulum_loop, rips
from numeric.models import cips as mcips
from numeric.models import rips as mrips

ROOT = Path(__file__).resolve().parents[1]
CS = dcips.symbols()
RS = drips.symbols()
CPARAMS = [CS.Mc, CS.m, CS.l, CS.J, CS.g, CS.b, CS.d, CS.ka]
P_RIPS = tuple(float(rips.resolve()[n]) for n in rips.PARAM_NAMES)  # as rips_plant()


# ------------------------------------------------------------------- the recipes replaced
def _tag(set_, damping, input_, sign):
    return f"{set_}_{'damped' if damping else 'undamped'}_{input_}_{'p' if sign > 0 else 'm'}"


def _old_cips_tf(set_, damping, input_, sign):
    import sympy

    tf = dcips.transfer_functions(set_, sign, damping, input_)
    exprs = {}
    for name, G in (("x", tf.x), ("theta", tf.theta)):
        num, den = sympy.fraction(sympy.cancel(G))
        pn, pd = sympy.Poly(num, CS.s), sympy.Poly(den, CS.s)
        lc = pd.LC()
        exprs.update({f"{name}_num_{k}": sympy.cancel(c / lc)
                      for k, c in enumerate(pn.all_coeffs())})
        exprs.update({f"{name}_den_{k}": sympy.cancel(c / lc)
                      for k, c in enumerate(pd.all_coeffs())})
    return exprs


def _rips_fixed_exprs(pvals, tilt):
    import sympy

    f = drips.state_equations("V", True, *drips.MODEL, tilt)
    sub = {sym: sympy.Float(v, 17) for sym, v in zip(RS.PARAMS, pvals, strict=True)}
    return {"thdd": f[2].xreplace(sub), "aldd": f[3].xreplace(sub)}


def _grouped():
    G = dcips.grouped_equations_of_motion()
    return {"xdd": G.xdd, "thdd": G.thdd}


CIPS_ACC_ARGS = [CS.xd, CS.th, CS.thd, CS.F, CS.sigma, CS.kappa, CS.Mt, CS.g, CS.b, CS.d]

#: (new generated function, old recipe: (name, exprs(), args, backend, cse))
CASES = {
    "cips coefficients exact u": (
        lambda: mcips.coefficients_fn("exact", "u"),
        lambda: ("cips_coefficients_exact_u", dcips.coefficients("exact", "u"), CPARAMS)),
    "cips coefficients approximated F": (
        lambda: mcips.coefficients_fn("approximated", "F"),
        lambda: ("cips_coefficients_approximated_F", dcips.coefficients("approximated", "F"),
                 CPARAMS)),
    "cips state space exact damped u -": (
        lambda: mcips.state_space_fn("exact", True, "u", -1),
        lambda: (f"cips_state_space_{_tag('exact', True, 'u', -1)}",
                 dict(zip("AB", dcips.state_space("exact", -1, True, "u")[:2], strict=True)),
                 CPARAMS)),
    "cips state space approximated undamped F +": (
        lambda: mcips.state_space_fn("approximated", False, "F", 1),
        lambda: (f"cips_state_space_{_tag('approximated', False, 'F', 1)}",
                 dict(zip("AB", dcips.state_space("approximated", 1, False, "F")[:2],
                          strict=True)), CPARAMS)),
    "cips transfer functions exact undamped u -": (
        lambda: mcips.transfer_functions_fn("exact", False, "u", -1)[0],
        lambda: (f"cips_tf_{_tag('exact', False, 'u', -1)}",
                 _old_cips_tf("exact", False, "u", -1), CPARAMS)),
    "cips accelerations numpy": (
        lambda: mcips.accelerations_fn("numpy"),
        lambda: ("cips_nonlinear_rhs", _grouped(), CIPS_ACC_ARGS)),
    "cips accelerations math (pendulum_loop)": (
        lambda: mcips.accelerations_fn("math"),
        lambda: ("cips_accelerations_scalar", _grouped(), CIPS_ACC_ARGS, "math")),
    "cips groups": (
        mcips.groups_fn,
        lambda: ("cips_parameter_groups",
                 {str(k): v for k, v in dcips.grouped_equations_of_motion().groups.items()},
                 CPARAMS)),
    "cips energy": (
        mcips.energy_fn,
        lambda: ("cips_energy", {"T": dcips.energies().T, "V": dcips.energies().V},
                 [CS.x, CS.xd, CS.th, CS.thd, CS.Mc, CS.m, CS.l, CS.J, CS.g])),
    "rips state space corrected": (
        lambda: mrips.state_space_fn("corrected"),
        lambda: ("rips_state_space_corrected",
                 dict(zip("AB", drips.state_space("corrected", damping=True)[:2], strict=True)),
                 list(RS.PARAMS))),
    "rips tf printed": (
        lambda: mrips.tf_coefficients_fn("printed"),
        lambda: ("rips_tf_printed", drips.tf_coefficients("printed", damping=True),
                 list(RS.PARAMS))),
    "rips accelerations tilt": (
        lambda: mrips.accelerations_fn(True),
        lambda: ("rips_nonlinear_rhs_tilt",
                 dict(zip(("thdd", "aldd"),
                          drips.state_equations("V", True, *drips.MODEL, True)[2:], strict=True)),
                 [RS.th, RS.al, RS.thd, RS.ald, RS.Vm, *RS.PARAMS])),
    "rips accelerations fixed numpy": (
        lambda: mrips.accelerations_fixed_fn(P_RIPS, False, "numpy"),
        lambda: ("rips_nonlinear_rhs_fixed", _rips_fixed_exprs(P_RIPS, False),
                 [RS.al, RS.thd, RS.ald, RS.Vm])),
    # before the move the single loop passed the arm angle too (unused by every formula)
    "rips accelerations fixed math (pendulum_loop)": (
        lambda: mrips.accelerations_fixed_fn(P_RIPS, False, "math"),
        lambda: ("rips_accelerations_scalar", _rips_fixed_exprs(P_RIPS, False),
                 [RS.th, RS.al, RS.thd, RS.ald, RS.Vm], "math")),
    "rips energy": (
        lambda: mrips.energy_fn(False),
        lambda: ("rips_energy", {"E": drips.energies(*drips.MODEL, False).E},
                 [RS.th, RS.al, RS.thd, RS.ald, *RS.PARAMS])),
}
DROPPED_ARGS = {"rips accelerations fixed math (pendulum_loop)": ["theta"]}


def _function(source: str) -> ast.FunctionDef:
    return next(n for n in ast.parse(source).body if isinstance(n, ast.FunctionDef))


def _body(fn: ast.FunctionDef) -> str:
    """The function's code after its docstring."""
    assert isinstance(fn.body[0], ast.Expr) and isinstance(fn.body[0].value, ast.Constant)
    return ast.dump(ast.Module(body=fn.body[1:], type_ignores=[]))


@pytest.mark.parametrize("case", sorted(CASES))
def test_generated_code_is_the_code_before_the_move(case):
    new, old = CASES[case]
    name, exprs, args, *rest = old()
    backend = rest[0] if rest else "numpy"
    before = _function(codegen.generate_source(name, exprs, args, "", backend, True))
    fn = new()
    after = _function(Path(fn.source_path).read_text(encoding="utf-8"))
    assert after.name == name
    assert _body(after) == _body(before)
    want = [a.arg for a in before.args.args if a.arg not in DROPPED_ARGS.get(case, [])]
    assert [a.arg for a in after.args.args] == want
    if DROPPED_ARGS.get(case):
        text = "\n".join(ast.unparse(s) for s in before.body[1:])
        for dropped in DROPPED_ARGS[case]:
            assert not re.search(rf"\b{dropped}\b", text)  # really unused before


def test_the_recipe_check_can_fail():
    """A different cse flag or backend changes the compared code (the check sees it)."""
    name, exprs, args = CASES["cips accelerations numpy"][1]()
    cse_on = _function(codegen.generate_source(name, exprs, args, "", "numpy", True))
    cse_off = _function(codegen.generate_source(name, exprs, args, "", "numpy", False))
    as_math = _function(codegen.generate_source(name, exprs, args, "", "math", True))
    assert len({_body(cse_on), _body(cse_off), _body(as_math)}) == 3


@pytest.mark.parametrize("case", sorted(CASES))
def test_every_argument_is_documented(case):
    fn = CASES[case][0]()
    params = {a.arg for a in _function(Path(fn.source_path).read_text("utf-8")).args.args}
    doc = inspect.getdoc(fn)
    section = doc.split("Parameters\n----------\n", 1)[1].split("\n\n", 1)[0]
    entries = dict(re.findall(r"^(\w+) : \w+\n    (\S.*)$", section, flags=re.M))
    assert set(entries) == params
    table = mcips.ARG_DOCS if case.startswith("cips") else mrips.ARG_DOCS
    assert all(entries[p] == table[p] for p in params)


def test_physical_names_of_the_tables():
    """The parameter descriptions name Table 5.1's / Table B.1's quantities."""
    for sym in CPARAMS:
        assert sym.name in mcips.ARG_DOCS
    for name in ("M_c", "m", "l", "J", "g", "b", "d"):
        assert "Table 5.1" in mcips.ARG_DOCS[name]
    for sym in RS.PARAMS:
        assert sym.name in mrips.ARG_DOCS
    for name in ("R_m", "k_t", "k_m", "M_r", "L_r", "M_p", "L_p", "J_r", "J_p"):
        assert "Table B.1" in mrips.ARG_DOCS[name]
    assert mrips.PARAM_NAMES == rips.PARAM_NAMES
    assert [s.name.replace("_", "") for s in RS.PARAMS] == list(mrips.PARAM_NAMES)


# -------------------------------------------------------------------------- one source
def test_the_simulators_generate_no_model_code_themselves():
    for mod in (cips, pendulum_loop):
        src = inspect.getsource(mod)
        assert "codegen.generate(" not in src and "from derive import codegen" not in src
    src = inspect.getsource(rips)
    assert src.count("codegen.generate(") == 1  # the SIMO matching of (3.33), not the model
    for old in ("_sym_params", "_coeff_fn", "_ss_fn", "_tf_fn", "_rhs_fn", "_groups",
                "_energy_fn"):
        assert not hasattr(cips, old)
    for old in ("_ss_fn", "_tf_fn", "_rhs_fn", "_rhs_fixed_fn", "_energy_fn"):
        assert not hasattr(rips, old)
    for old in ("_cips_rhs_fn", "_rips_rhs_fn"):
        assert not hasattr(pendulum_loop, old)


def test_the_single_loop_plants_call_the_model_functions():
    """numeric.pendulum_loop's nonlinear right-hand sides are the numeric.models functions
    (math backend), in the thesis's angle for the CIPS (Appendix A's is its negative)."""
    p = cips.Params()
    acc = mcips.accelerations_fn("math")
    sigma, kappa, Mt = p.J + p.m * p.l**2, p.m * p.l, p.Mc + p.m
    P = pendulum_loop.cips_plant(p)
    R = pendulum_loop.rips_plant()
    racc = mrips.accelerations_fixed_fn(P_RIPS, False, "math")
    rng = np.random.default_rng(5)
    for X, v in zip(rng.normal(size=(20, 4)).tolist(), rng.normal(size=20).tolist(),
                    strict=True):
        a = acc(X[1], -X[2], -X[3], p.ka * v, sigma, kappa, Mt, p.g, p.b, p.d)
        assert P.rhs(X, v) == (X[1], a["xdd"], X[3], -a["thdd"])
        r = racc(X[1], X[2], X[3], v)
        assert R.rhs(X, v) == (X[2], X[3], r["thdd"], r["aldd"])


# ------------------------------------------------------------------------ cross-checks
def test_numpy_and_math_backends_agree():
    """One formula, two backends: numpy's and the math module's elementary functions may differ
    in the last bits, so 1e-13 relative (a few ulp through the divisions)."""
    rng = np.random.default_rng(11)
    n = 50
    X = rng.normal(size=(n, 4))
    F = rng.normal(size=n) * 10
    grp = mcips.groups([np.asarray(v, float) for v in cips.Params().values()])
    fn, fm = mcips.accelerations_fn("numpy"), mcips.accelerations_fn("math")
    out = fn(X[:, 1], X[:, 2], X[:, 3], F, *grp)
    for k in range(n):
        m = fm(X[k, 1], X[k, 2], X[k, 3], F[k], *(float(g) for g in grp))
        np.testing.assert_allclose([m["xdd"], m["thdd"]], [out["xdd"][k], out["thdd"][k]],
                                   rtol=1e-13, atol=0)
    rn = mrips.accelerations_fixed_fn(P_RIPS, False, "numpy")
    rm = mrips.accelerations_fixed_fn(P_RIPS, False, "math")
    V = rng.normal(size=n) * 3
    out = rn(X[:, 1], X[:, 2], X[:, 3], V)
    for k in range(n):
        m = rm(X[k, 1], X[k, 2], X[k, 3], V[k])
        np.testing.assert_allclose([m["thdd"], m["aldd"]], [out["thdd"][k], out["aldd"][k]],
                                   rtol=1e-13, atol=0)


@pytest.mark.parametrize("tilt", [False, True])
def test_folded_parameters_equal_the_parameter_arguments(tilt):
    """The fixed-parameter RIPS accelerations equal the general ones at the same parameters
    (folding the numbers in reorders the operations: 1e-12 relative, 1e-12 absolute for
    accelerations that cancel to ~0)."""
    rng = np.random.default_rng(13)
    X = rng.normal(size=(40, 4))
    V = rng.normal(size=40) * 3
    fixed = mrips.accelerations_fixed_fn(P_RIPS, tilt, "numpy")(X[:, 1], X[:, 2], X[:, 3], V)
    full = mrips.accelerations_fn(tilt)(X[:, 0], X[:, 1], X[:, 2], X[:, 3], V, *P_RIPS)
    for k in ("thdd", "aldd"):
        np.testing.assert_allclose(fixed[k], full[k], rtol=1e-12, atol=1e-12)


def test_groups_are_the_papers_groups():
    p = cips.Params(m=0.3, l=0.5, J=0.08)
    sigma, kappa, Mt, g, b, d = mcips.groups([np.asarray(v, float) for v in p.values()])
    np.testing.assert_allclose([sigma, kappa, Mt], [p.J + p.m * p.l**2, p.m * p.l, p.Mc + p.m],
                               rtol=1e-15, atol=0)
    assert (g, b, d) == (p.g, p.b, p.d)


def test_unknown_backend_is_refused():
    with pytest.raises(ValueError, match="backend must be one of"):
        mcips.accelerations_fn("fortran")
    with pytest.raises(ValueError, match="backend must be one of"):
        mrips.accelerations_fixed_fn(P_RIPS, False, "fortran")
