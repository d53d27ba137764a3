"""Generated functions take named (keyword) arguments and document each one (issue 16 item 5).

- a generated function called by keyword (its argument names: the symbols' names made
  identifiers, ``inspect.signature`` lists them) gives exactly what the positional call gives,
  on both backends and with matrix outputs;
- :func:`derive.codegen.generate_cached` passes the argument descriptions of ``build()`` into
  the generated docstring (and still takes the four-item form);
- the numeric call sites (the plant file's coefficients, the plant file's adaptive law, the
  QRAWCP gain functions) document every argument, and the plant file's coefficients are matrix
  outputs that ``PlantFile.coefficients`` reads bit for bit as the entries.
"""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np
import pytest
import sympy

from derive import codegen

ROOT = Path(__file__).resolve().parents[1]
x, lam, y = sympy.symbols("x lambda y")


@pytest.fixture
def gen_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("PIDKIT_GEN_DIR", str(tmp_path / "gen"))
    codegen.clear_memory_cache()
    yield tmp_path / "gen"
    codegen.clear_memory_cache()


def _documented(f) -> list[str]:
    """The argument names that the generated docstring's Parameters section documents."""
    doc = f.__doc__
    assert "Parameters\n    ----------" in doc
    section = doc.split("----------", 1)[1].split("Returns", 1)[0]
    return [line.split(" : ")[0].strip() for line in section.splitlines() if " : " in line]


@pytest.mark.parametrize("backend", ["numpy", "math"])
def test_keyword_call_equals_positional_call(gen_dir, backend):
    exprs = {"u": sympy.sin(x * lam) + y**2, "M": sympy.Matrix([[x, lam * y], [1, x - y]])}
    f = codegen.generate("named", exprs, [x, lam, y], backend=backend,
                         arg_docs={"x": "the x", "lambda": "a keyword as a name", "y": "the y"})
    names = list(inspect.signature(f).parameters)
    assert names == ["x", "lambda_", "y"]
    assert _documented(f) == names
    vals = (0.3, -1.7, 2.5) if backend == "math" else (np.array([0.3, 1.1]), -1.7, 2.5)
    pos = f(*vals)
    kw = f(**dict(zip(names, vals, strict=True)))
    shuffled = f(y=vals[2], x=vals[0], lambda_=vals[1])
    for out in (kw, shuffled):
        assert out.keys() == pos.keys()
        for k in pos:
            assert np.array_equal(np.asarray(out[k]), np.asarray(pos[k]))
    if backend == "numpy":
        assert pos["M"].shape == (2, 2, 2)
    with pytest.raises(TypeError):
        f(vals[0], vals[1], vals[2], x=vals[0])


def test_generate_cached_documents_the_arguments_build_describes(gen_dir):
    def build5():
        return {"u": x + y}, [x, y], "doc", {"m": 1}, {"x": "first", "y": "second"}

    def build4():
        return {"u": x - y}, [x, y], "doc", {"m": 2}

    f, meta = codegen.generate_cached("cached_named", {"k": 5}, build5)
    assert meta == {"m": 1} and _documented(f) == ["x", "y"]
    assert "    first" in f.__doc__ and "    second" in f.__doc__
    assert f(y=2.0, x=5.0)["u"] == 7.0
    g, meta = codegen.generate_cached("cached_plain", {"k": 4}, build4)
    assert meta == {"m": 2} and "Parameters" not in g.__doc__ and g(y=2.0, x=5.0)["u"] == 3.0
    codegen.clear_memory_cache()  # from the manifest: no build
    f2, _ = codegen.generate_cached("cached_named", {"k": 5}, lambda: pytest.fail("rebuilt"))
    assert f2.__doc__ == f.__doc__


def test_plant_file_coefficients_are_matrix_outputs_with_documented_arguments(gen_dir):
    from derive import plantfile as dp
    from numeric.plant import _generated, load

    pf = load(ROOT / "examples" / "cips.toml")
    f, nnum, nden, nloop = _generated(pf.expressions)
    names = list(inspect.signature(f).parameters)
    assert names == [*pf.parameters, *(g.name for g in dp.gain_symbols())]
    assert _documented(f) == names
    rng = np.random.default_rng(3)
    vals = {k: float(p.nominal) * (1 + 0.1 * rng.standard_normal(4))
            for k, p in pf.parameters.items()}
    gains = tuple(rng.standard_normal(4) for _ in range(3))
    out = f(**vals, _Kp=gains[0], _Ki=gains[1], _Kd=gains[2])
    assert out["num"].shape == (4, 1, nnum) and out["loop"].shape == (4, 1, nloop)
    num, den, loop = pf.coefficients(vals, gains)
    for got, name in ((num, "num"), (den, "den"), (loop, "loop")):
        assert got.tobytes() == out[name][:, 0, :].tobytes()
    # the loop row is (3.19): s den + num (Kd s^2 + Kp s + Ki), constant term first
    for j in range(4):
        s_den = np.concatenate([[0.0], den[j]])
        pid = np.array([gains[1][j], gains[0][j], gains[2][j]])
        want = np.zeros(max(len(s_den), nnum + 2))
        want[:len(s_den)] += s_den
        want[:nnum + 2] += np.convolve(num[j], pid)
        np.testing.assert_allclose(loop[j], want[:nloop], rtol=1e-12, atol=1e-12)


def test_qrawcp_gain_functions_document_every_argument(gen_dir):
    from numeric import qrawcp as nq

    nq.matching_record.cache_clear()
    try:
        for n, kind, m in ((2, "kd", 0), (3, "s3", 0), (3, "value", 1)):
            f = nq.matching_record(n, kind, False, m).f
            names = list(inspect.signature(f).parameters)
            assert _documented(f) == names, (n, kind, m)
            assert "monic" in f.__doc__ and "delta" in names
    finally:
        nq.matching_record.cache_clear()
        nq.gain_function.cache_clear()
