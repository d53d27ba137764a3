"""numeric.plant_input.as_num_den: every plant description -> (num, den) float arrays; the
python-control entry points of numeric.lqr; the package exports (issue 12, item 5)."""

import importlib

import control
import numpy as np
import pytest
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st

import derive
import numeric
from derive.errors import InputError
from derive.parse import parse_plant
from numeric.lqr import canonical_form, lqr
from numeric.plant_input import as_num_den, is_plant


class FileLike:
    """The plant-file object's interface: ``as_floats() -> (num, den)``."""

    def __init__(self, num, den):
        self._pair = (num, den)

    def as_floats(self):
        return self._pair


class ToTf:
    def to_tf(self):
        return control.tf([2.0], [1.0, 3.0, 2.0])


def _same(got, num, den):
    np.testing.assert_array_equal(got[0], np.asarray(num, float))
    np.testing.assert_array_equal(got[1], np.asarray(den, float))


@pytest.mark.parametrize("plant, den", [
    ([2.0], [1.0, 3.0, 2.0]),
    (2.0, [1.0, 3.0, 2.0]),
    ("2", "s^2 + 3*s + 2"),
    ("2", "(s+1)*(s+2)"),
    ([0.0, 2.0], [0.0, 1.0, 3.0, 2.0]),  # leading zeros stripped
    (np.array([2.0]), np.array([1.0, 3.0, 2.0])),
])
def test_lists_numbers_strings(plant, den):
    _same(as_num_den(plant, den), [2.0], [1.0, 3.0, 2.0])


@pytest.mark.parametrize("plant", [
    ([2.0], [1.0, 3.0, 2.0]),
    ("2", "1 3 2"),
    (2, [1, 3, 2]),
    control.tf([2.0], [1.0, 3.0, 2.0]),
    parse_plant("2", "(s+1)*(s+2)"),
    FileLike([2.0], [1.0, 3.0, 2.0]),
    ToTf(),
    scipy.signal.TransferFunction([2.0], [1.0, 3.0, 2.0]),
])
def test_plant_objects(plant):
    _same(as_num_den(plant), [2.0], [1.0, 3.0, 2.0])
    assert is_plant(plant) == (not isinstance(plant, tuple))


def test_monic_normalises():
    num, den = as_num_den([3.0, 6.0], [2.0, 4.0, 8.0], monic=True)
    _same((num, den), [1.5, 3.0], [1.0, 2.0, 4.0])


def test_state_space_relative_degree_is_kept():
    """ss2tf-style numerators carry rounding in structurally zero coefficients (python-control
    gives 2.2e-15 s^2 for this plant): as_num_den returns the exact structure."""
    G = control.tf([1.0, 2.0], [1.0, 3.0, 3.0, 1.0])
    num, den = as_num_den(control.tf2ss(G))
    np.testing.assert_allclose(den, [1.0, 3.0, 3.0, 1.0], rtol=1e-13)
    assert num.size == 2  # relative degree 2, not a 1e-15 s^2 term
    np.testing.assert_allclose(num, [1.0, 2.0], rtol=1e-12)
    # with a feedthrough D the plant is biproper
    sys = control.ss(control.tf2ss(G).A, control.tf2ss(G).B, control.tf2ss(G).C, [[0.5]])
    num, den = as_num_den(sys)
    np.testing.assert_allclose(num, np.polyadd([1.0, 2.0], 0.5 * den), rtol=1e-12, atol=1e-13)


@st.composite
def tfs(draw):
    n = draw(st.integers(1, 6))
    m = draw(st.integers(0, n - 1))
    poles = [draw(st.floats(-10.0, 10.0)) for _ in range(n)]
    zeros = [draw(st.floats(-10.0, 10.0)) for _ in range(m)]
    k = draw(st.floats(0.1, 100.0)) * draw(st.sampled_from([-1.0, 1.0]))
    return k * np.poly(zeros) if m else np.array([k]), np.poly(poles)


@settings(max_examples=80, deadline=None)
@given(tf=tfs())
def test_state_space_round_trip(tf):
    """A random SISO TF through control.tf2ss (a different realisation from ours) and back:
    the same coefficients (relative 1e-9 of the largest coefficient) and the same degree."""
    num, den = tf
    got_num, got_den = as_num_den(control.tf2ss(control.tf(num, den)), monic=True)
    assert got_den.size == den.size and got_num.size == num.size
    scale_d = np.max(np.abs(den))
    scale_n = np.max(np.abs(num)) + scale_d * np.max(np.abs(num))
    np.testing.assert_allclose(got_den, den, rtol=0, atol=1e-9 * scale_d)
    np.testing.assert_allclose(got_num, num, rtol=0, atol=1e-9 * scale_n)


@pytest.mark.parametrize("plant, den, message", [
    ([0.0], [1.0, 2.0], "zero gain"),
    ([1.0], [0.0, 0.0], "denominator is zero"),
    ([1.0], [3.0], "order 0"),
    ([1.0, 0.0, 0.0], [1.0, 2.0], "improper plant: numerator degree 2 > denominator degree 1"),
    ([1.0], [1.0, float("inf")], "non-finite"),
    ("1", "1 2 x", "unknown name"),
    (b"1", [1.0, 2.0], "bytes"),
    ((1.0, 2.0), None, "ambiguous"),
    (object(), None, "a plant is"),
    (control.tf([1.0], [1.0, 1.0], 0.1), None, "continuous-time"),
    (control.tf([[[1.0]], [[1.0]]], [[[1.0, 1.0]], [[1.0, 2.0]]]), None, "SISO"),
    (control.tf([1.0], [1.0, 1.0]), [1.0, 2.0], "not both"),
    (control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[1.0]]), None, "order 0"),
])
def test_errors_are_one_line_input_errors(plant, den, message):
    with pytest.raises(InputError, match=message) as exc:
        as_num_den(plant, den)
    assert "\n" not in str(exc.value)


def test_lqr_takes_a_state_space_system():
    A, B = canonical_form([1.0, 4.0, 6.0, 4.0, 1.0])
    Q, R = np.diag([1.0, 2.0, 3.0, 4.0]), np.array([[0.5]])
    ref = lqr(A, B, Q, R)
    got = lqr(control.ss(A, B, np.eye(4), np.zeros((4, 1))), Q, R)
    np.testing.assert_array_equal(got.K, ref.K)
    np.testing.assert_array_equal(got.P, ref.P)
    # python-control's own lqr agrees (K, and the closed-loop poles)
    K, _, E = control.lqr(control.ss(A, B, np.eye(4), np.zeros((4, 1))), Q, R)
    np.testing.assert_allclose(got.K, K, rtol=1e-9)
    np.testing.assert_allclose(np.sort_complex(got.poles), np.sort_complex(E), rtol=1e-9)
    with pytest.raises(InputError, match="only Q and R"):
        lqr(control.ss(A, B, np.eye(4), np.zeros((4, 1))), Q, R, R)
    # a transfer function: the canonical form (3.12) of its denominator, B = e_n
    tf_res = lqr(control.tf([3.0], [1.0, 4.0, 6.0, 4.0, 1.0]), Q, R)
    np.testing.assert_array_equal(tf_res.K, ref.K)
    with pytest.raises(InputError, match="only Q and R"):
        lqr(control.tf([1.0], [1.0, 1.0]), Q, R, R)
    with pytest.raises(InputError, match="weights Q and R"):
        lqr(A, B, Q)
    with pytest.raises(InputError, match="continuous-time"):
        lqr(control.ss(A, B, np.eye(4), np.zeros((4, 1)), 0.1), Q, R)


def test_canonical_form_takes_a_plant():
    ref = canonical_form([2.0, 6.0, 4.0])
    for plant in (control.tf([1.0], [2.0, 6.0, 4.0]), parse_plant("1", "2*s^2 + 6*s + 4")):
        A, B = canonical_form(plant)
        np.testing.assert_array_equal(A, ref[0])
        np.testing.assert_array_equal(B, ref[1])


@pytest.mark.parametrize("package", [numeric, derive])
def test_package_exports_resolve(package):
    """Every name in a package's __all__ resolves (submodules lazily), and re-exports are the
    objects of their modules."""
    assert package.__all__ == sorted(package.__all__)
    for name in package.__all__:
        obj = getattr(package, name)
        assert obj is not None
        if isinstance(obj, type(importlib)):
            assert obj.__name__ == f"{package.__name__}.{name}"
    with pytest.raises(AttributeError):
        package.no_such_name  # noqa: B018


def test_short_imports():
    from derive import InputError as E
    from derive import parse_plant as pp
    from numeric import QrawcpResult
    from numeric import as_num_den as a

    assert E is InputError and pp is parse_plant and a is as_num_den
    assert QrawcpResult is numeric.qrawcp.QrawcpResult
    assert "qrawcp" in numeric.__all__ and "plant_input" in numeric.__all__
    assert "routh" in derive.__all__ and "qrawcp" in derive.__all__
