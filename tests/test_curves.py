"""Tests of fuzzyship.curves: power laws, PCHIP tables, plain callables and fitting."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal
from scipy import interpolate

from fuzzyship import (
    CallableResistance,
    DomainError,
    ParameterError,
    PowerLaw,
    ResistanceCurve,
    TabulatedResistance,
    as_curve,
    fit_power_law,
    linearize,
)

EXPONENTS = [0.3, 0.5, 0.8, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5]

# A table with a resistance "hump": steep, flat, then steep again (an inflection
# between each pair), as wave-making resistance curves look.
HUMP_SPEED = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
HUMP_FORCE = [0.0, 5.0, 6.0, 6.5, 12.0, 30.0]


def central_difference(f, u, h=1e-6):
    return (f(u + h) - f(u - h)) / (2 * h)


# --- PowerLaw ------------------------------------------------------------------------


@pytest.mark.parametrize("exponent", EXPONENTS)
def test_power_law_values_ahead_and_astern(exponent):
    c = 1.7
    curve = PowerLaw(c, exponent)
    u = np.array([-3.0, -1.0, -0.25, 0.0, 0.25, 1.0, 3.0])
    expected = [c * abs(x) ** (exponent - 1.0) * x if x != 0 else 0.0 for x in u.tolist()]
    assert_allclose(curve(u), expected, rtol=1e-14, atol=0)
    # eq. (1.2) ahead
    assert curve(2.0) == pytest.approx(c * 2.0**exponent, rel=1e-14)
    # odd symmetry: astern speeds are resisted the other way
    assert_array_equal(curve(-u), -curve(u))


@pytest.mark.parametrize("exponent", [0.3, 0.5, 0.8])
def test_power_law_is_zero_not_nan_at_rest_for_exponent_below_one(exponent):
    # regression: |u|**(l-1)*u used to give inf*0 = nan at u = 0 for l < 1
    curve = PowerLaw(2.0, exponent)
    assert curve(0.0) == 0.0
    assert np.all(np.isfinite(curve(np.linspace(-1, 1, 101))))


@pytest.mark.parametrize("exponent", EXPONENTS)
def test_power_law_derivative_matches_finite_differences(exponent):
    curve = PowerLaw(1.3, exponent)
    u = np.array([-4.0, -2.0, -0.5, 0.3, 1.0, 2.5, 4.0])
    assert_allclose(curve.derivative(u), central_difference(curve, u), rtol=1e-7)
    assert_allclose(curve.derivative(u), curve.derivative(-u), rtol=1e-15)  # R' is even


def test_power_law_derivative_at_rest():
    assert PowerLaw(1.0, 2.0).derivative(0.0) == 0.0
    assert PowerLaw(1.0, 1.0).derivative(0.0) == 1.0
    assert PowerLaw(1.0, 0.5).derivative(0.0) == math.inf


@pytest.mark.parametrize("exponent", [0.3, 0.5, 1.5, 2.0, 3.5])
def test_touch_speeds_solve_eq_1_7(exponent):
    curve = PowerLaw(2.0, exponent)
    ys, minus_ys = curve.touch_speeds(3.0)
    assert minus_ys == -ys
    assert float(curve.derivative(ys)) == pytest.approx(3.0, rel=1e-13)
    assert PowerLaw(2.0, 1.0).touch_speeds(3.0) == ()
    assert curve.touch_speeds(0.0) == ()


def test_power_law_is_immutable_and_stores_floats():
    curve = PowerLaw(2, 3)
    assert isinstance(curve.coefficient, float) and isinstance(curve.exponent, float)
    with pytest.raises(dataclasses.FrozenInstanceError):
        curve.exponent = 2.5
    assert PowerLaw(2, 3) == PowerLaw(2.0, 3.0)


@pytest.mark.parametrize("name", ["coefficient", "exponent"])
@pytest.mark.parametrize(
    "bad, shown",
    [
        (0.0, "0.0"),
        (-1.5, "-1.5"),
        (math.nan, "nan"),
        (math.inf, "inf"),
        (-math.inf, "-inf"),
    ],
)
def test_power_law_rejects_non_positive_or_non_finite(name, bad, shown):
    kwargs = {"coefficient": 1.0, "exponent": 2.0, name: bad}
    with pytest.raises(ParameterError, match=rf"{name} must be finite and > 0, got {shown}"):
        PowerLaw(**kwargs)


@pytest.mark.parametrize("name", ["coefficient", "exponent"])
@pytest.mark.parametrize("bad", ["2", None, True, [2.0]])
def test_power_law_rejects_non_numbers(name, bad):
    kwargs = {"coefficient": 1.0, "exponent": 2.0, name: bad}
    with pytest.raises(
        ParameterError, match=rf"{name} must be a real number, got {re.escape(repr(bad))}"
    ):
        PowerLaw(**kwargs)


def test_errors_are_value_errors():
    with pytest.raises(ValueError):
        PowerLaw(-1.0, 2.0)
    with pytest.raises(ValueError):
        TabulatedResistance([0, 1, 2], [0, 1, 2])(3.0)


# --- TabulatedResistance -------------------------------------------------------------


@pytest.fixture
def hump_table():
    return TabulatedResistance(HUMP_SPEED, HUMP_FORCE)


def test_table_passes_through_its_points(hump_table):
    assert_allclose(hump_table(HUMP_SPEED), HUMP_FORCE, rtol=1e-14, atol=1e-14)
    assert hump_table.domain == (0.0, 5.0)


def test_table_is_scipy_pchip(hump_table):
    u = np.linspace(0, 5, 57)
    assert_allclose(hump_table(u), interpolate.PchipInterpolator(HUMP_SPEED, HUMP_FORCE)(u))


def test_table_is_monotone_without_overshoot(hump_table):
    speed, force = np.array(HUMP_SPEED), np.array(HUMP_FORCE)
    for k in range(len(speed) - 1):
        u = np.linspace(speed[k], speed[k + 1], 401)
        r = hump_table(u)
        assert np.all(np.diff(r) >= 0), f"not monotone on [{speed[k]}, {speed[k + 1]}]"
        assert r.min() >= force[k] - 1e-12 and r.max() <= force[k + 1] + 1e-12
    assert np.all(hump_table.derivative(np.linspace(0, 5, 1001)) >= 0)


def test_table_derivative_matches_finite_differences(hump_table):
    u = np.array([0.2, 0.7, 1.5, 2.4, 3.3, 4.6])  # away from the knots (PCHIP is C1)
    assert_allclose(hump_table.derivative(u), central_difference(hump_table, u), rtol=1e-6)


@pytest.mark.parametrize("u, shown", [(-0.1, "-0.1"), (5.5, "5.5"), ([1.0, 6.0], "6.0")])
def test_table_refuses_to_extrapolate(hump_table, u, shown):
    msg = rf"speed {shown} m/s is outside the table's range \[0.0, 5.0\] m/s"
    with pytest.raises(DomainError, match=msg):
        hump_table(u)
    with pytest.raises(DomainError, match=msg):
        hump_table.derivative(u)


def test_table_interval_outside_domain(hump_table):
    with pytest.raises(DomainError, match=r"interval \[1.0, 6.0\] m/s leaves the curve's domain"):
        linearize(hump_table, 1.0, 6.0)


def test_table_copies_and_freezes_its_arrays():
    speed = np.array([0.0, 1.0, 2.0])
    force = np.array([0.0, 1.0, 4.0])
    table = TabulatedResistance(speed, force)
    speed[1] = 0.5  # the caller's arrays stay writable and unshared
    force[1] = 2.0
    assert_array_equal(table.speed, [0.0, 1.0, 2.0])
    assert_array_equal(table.force, [0.0, 1.0, 4.0])
    with pytest.raises(ValueError):
        table.speed[0] = 3.0
    assert table == TabulatedResistance([0, 1, 2], [0, 1, 4])
    assert hash(table) == hash(TabulatedResistance([0, 1, 2], [0, 1, 4]))
    assert eval(repr(table), {"TabulatedResistance": TabulatedResistance}) == table


@pytest.mark.parametrize(
    "speed, force, match",
    [
        (
            [0, 1, math.nan],
            [0, 1, 2],
            r"speed must be finite, got array of shape \(3,\) "
            r"containing nan",
        ),
        ([0, 1, 2], [0, math.inf, 2], r"force must be finite, got .* containing inf"),
        (
            [0, 2, 1],
            [0, 1, 2],
            r"speed must be strictly increasing, but speed\[2\] = 1.0 "
            r"follows speed\[1\] = 2.0",
        ),
        ([0, 1, 1], [0, 1, 2], r"speed must be strictly increasing, but speed\[2\] = 1.0"),
        (
            [0, 1, 2, 3],
            [0, 3, 2, 5],
            r"force must be strictly increasing, but force\[2\] = 2.0 "
            r"follows force\[1\] = 3.0",
        ),
        ([0, 1], [0, 1], r"at least 3 points, got 2 \(speed=\[0.0, 1.0\]\)"),
        ([0, 1, 2], [0, 1, 2, 3], r"equal length, got shapes \(3,\) and \(4,\)"),
        ([[0, 1, 2]], [[0, 1, 2]], r"1-D arrays of equal length, got shapes \(1, 3\)"),
        (["a", "b", "c"], [0, 1, 2], r"speed must be a real number or array of numbers"),
    ],
)
def test_table_rejects_bad_data(speed, force, match):
    with pytest.raises(ParameterError, match=match):
        TabulatedResistance(speed, force)


# --- CallableResistance and as_curve -------------------------------------------------


def scalar_only(u):
    """Uses math and an if-statement, so it cannot take an array."""
    if u < 1.0:
        return 2.0 * u
    return 2.0 * math.exp(u - 1.0)


def test_callable_vectorised_function():
    curve = as_curve(lambda u: u**2 + 3 * np.sin(u) + 10 * u)
    assert isinstance(curve, CallableResistance)
    u = np.linspace(-3, 4, 9)
    assert_allclose(curve(u), u**2 + 3 * np.sin(u) + 10 * u, rtol=1e-15)
    assert curve.domain == (-math.inf, math.inf)


@pytest.mark.parametrize("function", [scalar_only, lambda u: 2.0 * math.expm1(u) + u])
def test_callable_scalar_only_function(function):
    curve = as_curve(function)
    u = np.array([[0.0, 0.5], [1.0, 2.5]])
    expected = np.array([[function(x) for x in row] for row in u.tolist()])
    out = curve(u)
    assert out.shape == (2, 2)
    assert_allclose(out, expected, rtol=1e-15)
    assert curve(1.5) == pytest.approx(function(1.5))
    assert np.ndim(curve(1.5)) == 0
    assert curve(np.array([0.5])).shape == (1,)


def test_callable_constant_result_is_broadcast():
    assert_array_equal(as_curve(lambda u: 5.0)(np.zeros(3)), [5.0, 5.0, 5.0])


def test_callable_derivative_by_central_differences():
    curve = as_curve(lambda u: u**3 + u)
    u = np.array([-2.0, 0.0, 1.5])
    assert_allclose(curve.derivative(u), 3 * u**2 + 1, rtol=1e-8, atol=1e-9)
    bounded = CallableResistance(lambda u: u**2, domain=(0.0, 2.0))
    # one-sided at the ends of the domain, never evaluated outside it
    assert_allclose(bounded.derivative(np.array([0.0, 2.0])), [0.0, 4.0], atol=1e-5)


def test_callable_non_finite_value_names_the_speed():
    curve = as_curve(lambda u: np.where(u > 2.0, np.nan, u))
    with pytest.raises(ParameterError, match=r"non-finite value at u=3.0"):
        curve(np.array([1.0, 3.0]))
    with pytest.raises(ParameterError, match=r"non-finite value at u="):
        curve(2.5)


def test_as_curve_passes_curves_through_and_refuses_non_callables():
    pl = PowerLaw(1.0, 2.0)
    assert as_curve(pl) is pl
    assert isinstance(pl, ResistanceCurve)
    with pytest.raises(ParameterError, match=r"curve must be a ResistanceCurve \(PowerLaw, "
                                             r".* got 3.5"):
        as_curve(3.5)
    with pytest.raises(ParameterError, match=r"resistance must be callable, got 'R'"):
        CallableResistance("R")


# --- fit_power_law -------------------------------------------------------------------


@pytest.mark.parametrize("coefficient, exponent", [(12.5, 2.3), (1.0, 2.0), (400.0, 0.6)])
def test_fit_recovers_exact_power_law(coefficient, exponent):
    u = np.linspace(0.5, 8.0, 12)
    fit = fit_power_law(u, coefficient * u**exponent)
    assert fit.coefficient == pytest.approx(coefficient, rel=1e-9)
    assert fit.exponent == pytest.approx(exponent, rel=1e-9)
    assert fit.relative_residual < 1e-10
    assert fit.curve == PowerLaw(fit.coefficient, fit.exponent)


def test_fit_noisy_data_reports_a_sensible_residual():
    rng = np.random.default_rng(20130269)
    u = np.linspace(1.0, 10.0, 40)
    clean = 30.0 * u**2.1
    force = clean * (1 + 0.02 * rng.standard_normal(u.size))
    fit = fit_power_law(u, force)
    assert fit.exponent == pytest.approx(2.1, abs=0.05)
    assert fit.coefficient == pytest.approx(30.0, rel=0.1)
    # the residual is the rms force misfit [N] of the returned curve
    rms = np.sqrt(np.mean((fit.curve(u) - force) ** 2))
    assert fit.residual == pytest.approx(rms, rel=1e-12)
    assert fit.relative_residual == pytest.approx(rms / np.sqrt(np.mean(force**2)), rel=1e-12)
    assert 0.002 < fit.relative_residual < 0.05
    # least squares: no worse than the noise-free truth
    assert fit.residual <= np.sqrt(np.mean((clean - force) ** 2)) * (1 + 1e-9)


@pytest.mark.parametrize(
    "speed, force, match",
    [
        ([1, 2, math.nan], [1, 4, 9], r"speed must be finite, got .* containing nan"),
        ([1, 2, 3], [1, math.inf, 9], r"force must be finite, got .* containing inf"),
        ([1, 2, 3], [1, 4, 9, 16], r"equal lengths >= 2, got 3 and 4"),
        ([1], [1], r"equal lengths >= 2, got 1 and 1"),
        ([1, -2, 3], [1, 4, 9], r"speed > 0 at every point, got speed\[1\] = -2.0"),
        ([1, 2, 3], [1, 0, 9], r"force > 0 at every point, got force\[1\] = 0.0"),
        ([2, 2, 2], [1, 4, 9], r"speed needs at least 2 distinct values, got \[2.0, 2.0, 2.0\]"),
    ],
)
def test_fit_rejects_bad_data(speed, force, match):
    with pytest.raises(ParameterError, match=match):
        fit_power_law(speed, force)


@settings(max_examples=40, deadline=None)
@given(
    coefficient=st.floats(0.01, 1e4),
    exponent=st.floats(0.3, 3.5),
)
def test_fit_round_trip(coefficient, exponent):
    u = np.geomspace(0.2, 5.0, 9)
    fit = fit_power_law(u, PowerLaw(coefficient, exponent)(u))
    assert fit.exponent == pytest.approx(exponent, rel=1e-8)
    assert fit.coefficient == pytest.approx(coefficient, rel=1e-8)
