"""Tests of fuzzyship.linearize: secant, tangent, supporting lines and the band (1.17).

Reference values are from Mielewczyk (2013), "Linearization of the ship equations of
motion", Journal of KONES 20(2), Sect. 2 (see docs/paper.md).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from fuzzyship import (
    DomainError,
    Linearization,
    ParameterError,
    PowerLaw,
    TabulatedResistance,
    as_curve,
    linearize,
)
from fuzzyship.linearize import exponential_band

QUADRATIC = PowerLaw(1.0, 2.0)  # R = y**2 of the worked example (2.1)

# (interval, a, b, B, Ys, speed band (b - B)/a, source)
PAPER_LINES = [
    ((1.0, 4.0), 5.0, -4.0, -6.25, 2.5, 0.45, "eqs. (2.3), (2.4), band in text after (2.17)"),
    ((2.0, 4.0), 6.0, -8.0, -9.0, 3.0, 0.1667, "eqs. (2.11), (2.12) first/third, (2.17)"),
    ((1.2, 2.0), 3.2, -2.4, -2.56, 1.6, 0.05, "eqs. (2.11), (2.12) second sub-interval"),
]

EXPONENTS = [0.3, 0.5, 0.8, 1.5, 2.0, 2.5, 3.0, 3.5]

HUMP_TABLE = TabulatedResistance([0.0, 1.0, 2.0, 3.0, 4.0, 5.0], [0.0, 5.0, 6.0, 6.5, 12.0, 30.0])
# concave then convex: one inflection near 2 m/s
INFLECTION_TABLE = TabulatedResistance([0.0, 0.5, 1.0, 2.0, 3.0, 3.5], [0, 3, 4.5, 5.5, 8, 12])


def wavy(u):
    return u**2 + 3 * np.sin(u) + 10 * u


def scalar_only(u):
    """Uses math and an if-statement: a plain scalar callable."""
    if u < 0.0:
        return 4.0 * u - 0.5 * u * u
    return 4.0 * u + math.exp(u) - 1.0


# (curve, u_a, u_b) on which the supporting lines must bound and touch R
BOUNDED_CASES = {
    **{f"power {n} ahead": (PowerLaw(1.7, n), 0.5, 4.0) for n in EXPONENTS},
    **{f"power {n} from rest": (PowerLaw(1.7, n), 0.0, 3.0) for n in EXPONENTS},
    **{f"power {n} across zero": (PowerLaw(1.7, n), -3.0, 2.0) for n in EXPONENTS},
    **{f"power {n} astern": (PowerLaw(1.7, n), -4.0, -1.0) for n in EXPONENTS},
    "hump table": (HUMP_TABLE, 0.0, 5.0),
    "hump table inside": (HUMP_TABLE, 0.5, 3.7),
    "inflection table": (INFLECTION_TABLE, 0.2, 3.5),
    "u**2 + 3 sin u + 10 u": (wavy, -3.0, 4.0),
    "u**2 + 3 sin u + 10 u far": (wavy, -1.0, 12.0),
    "scalar-only callable": (scalar_only, -2.0, 2.0),
    "exp (convex)": (np.exp, -1.0, 2.0),
    "sqrt (concave)": (lambda u: np.sqrt(u), 0.1, 4.0),
}


def dense_grid(lin: Linearization, n=20001):
    return np.unique(np.concatenate([np.linspace(lin.u_a, lin.u_b, n), [lin.touch_point]]))


# --- the paper's values -----------------------------------------------------------------


@pytest.mark.parametrize("numeric", [False, True], ids=["closed form", "numeric"])
@pytest.mark.parametrize("interval, a, b, big_b, ys, band, source", PAPER_LINES)
def test_paper_secant_and_tangent(interval, a, b, big_b, ys, band, source, numeric):
    curve = (lambda y: y**2) if numeric else QUADRATIC
    lin = linearize(curve, *interval)
    assert lin.slope == pytest.approx(a, rel=1e-12), source
    assert lin.secant_intercept == pytest.approx(b, rel=1e-12), source
    assert lin.tangent_intercept == pytest.approx(big_b, rel=1e-12), source
    assert lin.touch_point == pytest.approx(ys, rel=1e-7), source  # numeric: ~sqrt(eps)
    assert (lin.upper_intercept, lin.lower_intercept) == pytest.approx((b, big_b), rel=1e-12)
    # the band is printed to 4 decimals (0.1667 for 1/6)
    assert lin.speed_band == pytest.approx(band, abs=5e-5), source


def test_paper_band_2_17_in_time():
    lin = linearize(QUADRATIC, 2.0, 4.0)
    t = np.linspace(0.0, 2.0, 21)
    # (2.17): 2Δ1 = (b1 - B1)/a1 (1 - exp(-6 t)) -> 0.1667
    assert_allclose(lin.band(t), (1.0 / 6.0) * (1 - np.exp(-6.0 * t)), rtol=1e-13, atol=1e-16)
    assert float(lin.band(10.0)) == pytest.approx(0.1667, abs=5e-5)
    assert float(linearize(QUADRATIC, 1.0, 4.0).band(20.0)) == pytest.approx(0.45, rel=1e-12)


# --- invariants -------------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(
    exponent=st.floats(0.3, 3.5),
    coefficient=st.floats(0.1, 100.0),
    u_a=st.floats(-5.0, 5.0),
    width=st.floats(1e-2, 8.0),
)
def test_secant_exact_at_both_ends_and_tangent_touches(exponent, coefficient, u_a, width):
    curve = PowerLaw(coefficient, exponent)
    u_b = u_a + width
    lin = linearize(curve, u_a, u_b)
    scale = max(abs(float(curve(u_a))), abs(float(curve(u_b))))
    assert float(lin.secant(u_a)) == pytest.approx(float(curve(u_a)), abs=1e-12 * scale)
    assert float(lin.secant(u_b)) == pytest.approx(float(curve(u_b)), abs=1e-12 * scale)
    ys = lin.touch_point
    assert u_a <= ys <= u_b
    assert float(lin.tangent(ys)) == pytest.approx(float(curve(ys)), abs=1e-12 * scale)
    # and the lines bound R between the ends
    u = np.linspace(u_a, u_b, 2001)
    r = curve(u)
    assert np.all(lin.lower(u) <= r + 1e-9 * scale)
    assert np.all(r <= lin.upper(u) + 1e-9 * scale)


@pytest.mark.parametrize("case", BOUNDED_CASES.values(), ids=BOUNDED_CASES.keys())
def test_secant_and_tangent_of_any_curve(case):
    curve, u_a, u_b = case
    lin = linearize(curve, u_a, u_b)
    r = as_curve(curve)
    scale = max(abs(float(r(u_a))), abs(float(r(u_b))), 1.0)
    assert float(lin.secant(u_a)) == pytest.approx(float(r(u_a)), abs=1e-12 * scale)
    assert float(lin.secant(u_b)) == pytest.approx(float(r(u_b)), abs=1e-12 * scale)
    assert float(lin.tangent(lin.touch_point)) == pytest.approx(
        float(r(lin.touch_point)), abs=1e-9 * scale
    )
    # the tangent is one of the two supporting lines
    assert lin.tangent_intercept in (lin.upper_intercept, lin.lower_intercept)
    assert lin.lower_intercept <= lin.secant_intercept <= lin.upper_intercept


@pytest.mark.parametrize("case", BOUNDED_CASES.values(), ids=BOUNDED_CASES.keys())
def test_supporting_lines_bound_and_touch(case):
    curve, u_a, u_b = case
    lin = linearize(curve, u_a, u_b)
    u = dense_grid(lin)
    r = as_curve(curve)(u)
    scale = float(np.max(np.abs(r)))
    above = lin.upper(u) - r
    below = r - lin.lower(u)
    # they bound R on the whole interval ...
    assert above.min() >= -1e-9 * scale, f"upper line cuts R by {-above.min():.3g} N"
    assert below.min() >= -1e-9 * scale, f"lower line cuts R by {-below.min():.3g} N"
    # ... and are tight: each touches R somewhere (grid spacing limits the check)
    assert above.min() <= 1e-7 * scale
    assert below.min() <= 1e-7 * scale
    assert lin.force_band >= 0.0 and lin.speed_band >= 0.0


@pytest.mark.parametrize("exponent", [1.5, 2.0, 2.5, 3.0, 3.5])
@pytest.mark.parametrize("interval", [(0.0, 1.0), (1.0, 4.0), (2.0, 3.0)])
def test_convex_upper_is_secant_lower_is_tangent(exponent, interval):
    curve = PowerLaw(2.0, exponent)
    lin = linearize(curve, *interval)
    assert lin.upper_intercept == lin.secant_intercept
    assert lin.lower_intercept == lin.tangent_intercept
    assert lin.tangent_intercept < lin.secant_intercept
    assert float(curve.derivative(lin.touch_point)) == pytest.approx(lin.slope, rel=1e-12)
    # the tangent lies below the convex arc on the interval and beyond it
    u = np.linspace(0.0, 5 * interval[1], 5001)
    r = curve(u)
    assert np.all(lin.tangent(u) <= r + 1e-12 * r.max())
    # the secant lies above it only between the ends
    inside = (u >= interval[0]) & (u <= interval[1])
    assert np.all(lin.secant(u[inside]) >= r[inside] - 1e-12 * r.max())
    assert np.all(lin.secant(u[u > interval[1] * 1.01]) < r[u > interval[1] * 1.01])


@pytest.mark.parametrize("exponent", [0.3, 0.5, 0.8])
@pytest.mark.parametrize("interval", [(0.0, 1.0), (1.0, 4.0), (2.0, 3.0)])
def test_concave_swaps_upper_and_lower(exponent, interval):
    curve = PowerLaw(2.0, exponent)
    lin = linearize(curve, *interval)
    assert lin.upper_intercept == lin.tangent_intercept
    assert lin.lower_intercept == lin.secant_intercept
    assert lin.tangent_intercept > lin.secant_intercept
    assert float(curve.derivative(lin.touch_point)) == pytest.approx(lin.slope, rel=1e-12)
    u = np.linspace(1e-3, 5 * interval[1], 5001)
    r = curve(u)
    assert np.all(lin.tangent(u) >= r - 1e-12 * r.max())  # above the concave arc


def test_convex_callable_beyond_the_interval():
    lin = linearize(np.exp, -1.0, 2.0)
    # R(u_b) - a*u_b and b = R(u_a) - a*u_a differ by round-off only
    assert lin.upper_intercept == pytest.approx(lin.secant_intercept, rel=1e-14)
    assert lin.lower_intercept == lin.tangent_intercept
    assert lin.touch_point == pytest.approx(math.log(lin.slope), rel=1e-7)
    u = np.linspace(-6.0, 7.0, 4001)
    assert np.all(lin.tangent(u) <= np.exp(u) + 1e-12)


@pytest.mark.parametrize(
    "curve, interval",
    [
        (PowerLaw(2.0, 1.0), (1.0, 5.0)),  # closed form
        (PowerLaw(2.0, 1.0), (-2.0, 3.0)),  # numeric path (astern)
        (lambda u: 3 * u + 2, (-1.0, 5.0)),
        (TabulatedResistance([0, 1, 2, 3], [1, 3, 5, 7]), (0.3, 2.9)),
    ],
    ids=["power 1", "power 1 astern", "callable", "collinear table"],
)
def test_straight_line_is_its_own_secant_and_tangent(curve, interval):
    lin = linearize(curve, *interval)
    assert lin.secant_intercept == lin.tangent_intercept
    assert lin.upper_intercept == lin.lower_intercept
    assert lin.force_band == 0.0 and lin.speed_band == 0.0
    assert np.all(lin.band(np.linspace(0, 10, 11)) == 0.0)
    u = np.linspace(*interval, 11)
    assert_allclose(lin.secant(u), as_curve(curve)(u), rtol=1e-14)


@pytest.mark.parametrize("exponent", [1.5, 2.0, 3.5])
def test_midline_is_minimax_for_convex_curves(exponent):
    curve = PowerLaw(1.0, exponent)
    lin = linearize(curve, 1.0, 4.0)
    u = dense_grid(lin)
    err = curve(u) - lin.midline(u)
    half = lin.force_band / 2
    assert np.max(np.abs(err)) == pytest.approx(half, rel=1e-12)
    # equioscillation: -, +, - at u_a, Ys, u_b (three alternation points)
    extremes = curve(np.array([1.0, lin.touch_point, 4.0])) - lin.midline(
        np.array([1.0, lin.touch_point, 4.0])
    )
    assert_allclose(extremes, [half, -half, half], rtol=1e-12)


@pytest.mark.parametrize("exponent", EXPONENTS)
@pytest.mark.parametrize("interval", [(0.0, 2.0), (0.5, 4.0), (2.0, 3.0), (0.01, 10.0)])
def test_closed_form_agrees_with_numeric_path(exponent, interval):
    curve = PowerLaw(1.7, exponent)
    closed = linearize(curve, *interval)
    numeric = linearize(lambda u: curve(u), *interval)
    scale = max(float(curve(interval[1])), 1.0)
    for name in ("secant_intercept", "tangent_intercept", "upper_intercept", "lower_intercept"):
        assert getattr(numeric, name) == pytest.approx(getattr(closed, name), abs=1e-9 * scale), (
            name
        )
    assert numeric.slope == pytest.approx(closed.slope, rel=1e-12)
    assert numeric.speed_band == pytest.approx(closed.speed_band, rel=1e-9, abs=1e-12)
    # R - a*u is flat at its extremum, so its location is only known to ~sqrt(eps)
    assert numeric.touch_point == pytest.approx(closed.touch_point, rel=1e-6)


@pytest.mark.parametrize("exponent", EXPONENTS)
@pytest.mark.parametrize("interval", [(-3.0, 2.0), (-4.0, -1.0), (-1.0, 0.0)])
def test_astern_power_law_agrees_with_numeric_search(exponent, interval):
    curve = PowerLaw(1.7, exponent)
    exact = linearize(curve, *interval)  # stationary points of eq. (1.7)
    numeric = linearize(lambda u: curve(u), *interval)
    scale = max(abs(float(curve(interval[0]))), abs(float(curve(interval[1]))))
    assert numeric.upper_intercept == pytest.approx(exact.upper_intercept, abs=1e-9 * scale)
    assert numeric.lower_intercept == pytest.approx(exact.lower_intercept, abs=1e-9 * scale)


def test_astern_interval_mirrors_ahead_interval():
    # R is odd, so the band of [-4, -1] equals that of [1, 4]
    for exponent in EXPONENTS:
        curve = PowerLaw(1.0, exponent)
        ahead, astern = linearize(curve, 1.0, 4.0), linearize(curve, -4.0, -1.0)
        assert astern.slope == pytest.approx(ahead.slope, rel=1e-14)
        assert astern.speed_band == pytest.approx(ahead.speed_band, rel=1e-12)
        assert astern.touch_point == pytest.approx(-ahead.touch_point, rel=1e-12)


# --- the band (1.17) --------------------------------------------------------------------


@pytest.mark.parametrize("mass", [1.0, 3.5, 1e4])
@pytest.mark.parametrize("t0", [0.0, 1.25])
def test_band_is_eq_1_17_with_mass(mass, t0):
    lin = linearize(QUADRATIC, 1.0, 4.0)
    a, b, big_b = lin.slope, lin.secant_intercept, lin.tangent_intercept
    t = t0 + np.linspace(0.0, 5.0, 51) * mass
    expected = (b - big_b) / a * (1 - np.exp(a * (t0 - t) / mass))
    assert_allclose(lin.band(t, t0=t0, mass=mass), expected, rtol=1e-13, atol=1e-16)
    assert float(lin.band(t0, t0=t0, mass=mass)) == 0.0
    assert np.all(np.diff(lin.band(t, t0=t0, mass=mass)) > 0)
    # tends to (b - B)/a
    assert float(lin.band(t0 + 100 * mass, t0=t0, mass=mass)) == pytest.approx(
        lin.speed_band, rel=1e-14
    )


@pytest.mark.parametrize("mass", [1.0, 2.0])
def test_band_is_the_gap_of_the_two_linear_models(mass):
    """(1.10)-(1.17): solve both linear ODEs of the example (2.1) and compare."""
    lin = linearize(QUADRATIC, 1.0, 4.0)
    a = lin.slope

    def force(t):
        return t**2 + 1.0

    def rhs(t, y):
        return [
            (force(t) - a * y[0] - lin.secant_intercept) / mass,
            (force(t) - a * y[1] - lin.tangent_intercept) / mass,
        ]

    t = np.linspace(0.0, 4.0, 41)
    sol = solve_ivp(rhs, (0.0, 4.0), [4.0, 4.0], t_eval=t, rtol=1e-11, atol=1e-12)
    assert sol.success
    assert_allclose(sol.y[1] - sol.y[0], lin.band(t, mass=mass), atol=1e-9)


def test_exponential_band_edge_cases():
    assert_allclose(exponential_band([1.0, 3.0], 2.0, 0.0, t0=1.0, mass=4.0), [0.0, 1.0])
    assert_allclose(exponential_band(2.0, 1.0, -1.0), math.expm1(2.0))  # growing
    with pytest.raises(ParameterError, match=r"t must be >= t0 = 1.0, got min\(t\) = 0.5"):
        exponential_band([0.5, 2.0], 1.0, 1.0, t0=1.0)
    with pytest.raises(ParameterError, match=r"t must be finite, got nan"):
        exponential_band(math.nan, 1.0, 1.0)


@pytest.mark.parametrize("mass, shown", [(0.0, "0.0"), (-2.0, "-2.0"), (math.inf, "inf")])
def test_band_rejects_bad_mass(mass, shown):
    with pytest.raises(ParameterError, match=rf"mass must be finite and > 0, got {shown}"):
        linearize(QUADRATIC, 1.0, 4.0).band(1.0, mass=mass)


# --- errors -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "u_a, u_b, match",
    [
        (2.0, 1.0, r"u_a must be < u_b, got u_a=2.0 and u_b=1.0 \[m/s\]"),
        (1.5, 1.5, r"u_a must be < u_b, got u_a=1.5 and u_b=1.5"),
        (math.nan, 1.0, r"u_a must be finite, got nan"),
        (0.0, math.inf, r"u_b must be finite, got inf"),
        (-math.inf, 1.0, r"u_a must be finite, got -inf"),
        ("fast", 1.0, r"u_a must be a real number or array of numbers, got 'fast'"),
    ],
)
def test_bad_interval(u_a, u_b, match):
    with pytest.raises(ParameterError, match=match):
        linearize(QUADRATIC, u_a, u_b)


@pytest.mark.parametrize(
    "curve, interval, slope",
    [
        (lambda u: -u, (0.0, 1.0), "-1.0"),
        (lambda u: 5.0, (0.0, 1.0), "0.0"),
        (lambda u: (u - 2.0) ** 2, (0.0, 3.0), "-1.0"),
    ],
    ids=["decreasing", "constant", "falls overall"],
)
def test_non_increasing_callable(curve, interval, slope):
    match = (
        rf"R\(u\) must increase over \[{interval[0]}, {interval[1]}\] m/s, "
        rf"but its secant slope is {slope} N s/m"
    )
    with pytest.raises(ParameterError, match=match):
        linearize(curve, *interval)


def test_other_bad_arguments():
    with pytest.raises(ParameterError, match=r"curve must be a ResistanceCurve "
                                             r"\(PowerLaw, .* got 'y\*\*2'"):
        linearize("y**2", 1.0, 4.0)
    with pytest.raises(DomainError, match=r"interval \[-1.0, 4.0\] m/s leaves the curve's domain"):
        linearize(HUMP_TABLE, -1.0, 4.0)


def test_linearization_is_immutable():
    lin = linearize(QUADRATIC, 1.0, 4.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        lin.slope = 1.0
