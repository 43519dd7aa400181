"""Tests of fuzzyship.bounds: closed forms, numerical solutions, switching, exits.

Reference: A. Mielewczyk, "Linearization of the ship equations of motion", Journal of
KONES Powertrain and Transport 20(2), 2013, pp. 269-275 (eqs. 1.10-1.17, 2.1-2.30).
The paper's tables themselves are checked in test_paper.py.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from numpy.polynomial import Polynomial
from scipy.integrate import solve_ivp

from fuzzyship import DomainWarning, Linearization, ParameterError, PowerLaw, bounds, linearize
from fuzzyship.bounds import (
    BoundsResult,
    DomainExit,
    LinearSolution,
    as_thrust,
    bounding_solutions,
    integration_constant,
    linear_solution,
    particular_solution,
    subinterval_bounds,
    track_bounds,
)
from fuzzyship.errors import DomainError

SQUARE = PowerLaw(1.0, 2.0)  # R = y**2 of eq. (2.1)
PAPER_FORCE = Polynomial([1.0, 0.0, 1.0])  # F = t**2 + 1 of eq. (2.1)


def exact_speed(curve, thrust, t, u0, mass=1.0, t0=0.0):
    """Reference solution of ``m du/dt = T(t) - R(u)``: solve_ivp, rtol 1e-10, atol 1e-13."""
    f = thrust  # a Polynomial or a callable of t
    sol = solve_ivp(lambda s, y: [(f(s) - curve(y[0])) / mass], (t0, float(np.max(t))), [u0],
                    method="DOP853", rtol=1e-10, atol=1e-13, dense_output=True)
    assert sol.success
    return sol.sol(t)[0]


def quiet(func, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DomainWarning)
        return func(*args, **kwargs)


def exit_times(res, trajectory):
    """Times [s] at which the ``trajectory`` bound left the range."""
    return tuple(e.time for e in res.exits if e.trajectory == trajectory)


# -- closed form: the paper's constants ----------------------------------------------


class TestPaperConstants:
    """Eqs. (2.3)-(2.8) and (2.13)-(2.16): lines and constants of the worked example."""

    def test_eq_2_7_2_8_d_and_D(self):
        lin = linearize(SQUARE, 1.0, 4.0)  # Sc = 5y - 4, St = 5Y - 6.25 (2.3, 2.4)
        res = bounding_solutions(lin, PAPER_FORCE, [0.5], 4.0)
        assert res.lower_constants[0] == pytest.approx(2.984, abs=1e-12)  # d, eq. (2.7)
        assert res.upper_constants[0] == pytest.approx(2.534, abs=1e-12)  # D, eq. (2.8)
        assert integration_constant(PAPER_FORCE, 5.0, -4.0, 0.0, 4.0) == pytest.approx(2.984)

    def test_eq_2_7_particular_solution(self):
        # y = d e^{-5t} + t (t - 2/5)/5 + 2/125 + 1/5 + 4/5
        q = particular_solution(PAPER_FORCE, 5.0, -4.0)
        expected = Polynomial([2 / 125 + 1 / 5 + 4 / 5, -2 / 25, 1 / 5])
        np.testing.assert_allclose(q.coef, expected.coef, atol=1e-15)

    def test_eq_2_15_2_16_d1_D1(self):
        lin = linearize(SQUARE, 2.0, 4.0)  # Sc1 = 6y - 8, St1 = 6Y - 9 (2.11, 2.12)
        res = bounding_solutions(lin, PAPER_FORCE, [0.1], 4.0)
        assert round(res.lower_constants[0], 4) == 2.4907  # d1, eq. (2.15)
        assert round(res.upper_constants[0], 4) == 2.3241  # D1, eq. (2.16)
        # exactly 4 - (9/6 + 2/216) and 4 - (10/6 + 2/216)
        assert res.lower_constants[0] == pytest.approx(4 - 1.5 - 2 / 216, abs=1e-14)
        assert res.upper_constants[0] == pytest.approx(4 - 10 / 6 - 2 / 216, abs=1e-14)

    def test_eq_2_23_2_28_later_constants_follow_the_switching_times(self):
        res = quiet(subinterval_bounds, SQUARE, [1.2, 2, 4], PAPER_FORCE, [4.0], 4.0,
                    extrapolate=True)
        d = res.lower_constants
        big_d = res.upper_constants
        # The exact switching times give D2 = 2.449376 (printed 2.449332 for the printed,
        # 5.7e-6 s early, time 0.328201) and D3 = -27519.96 (printed -27520).
        assert big_d[1] == pytest.approx(2.449332, abs=5e-5)
        assert round(big_d[2]) == -27520
        assert d[1] == pytest.approx(2.148972, abs=3e-5)
        assert d[2] == pytest.approx(-12791, abs=1.0)
        # each constant is (2 - Q(t_switch)) exp(a t_switch), eqs. (2.23), (2.24), (2.27)
        for seg in res.lower_segments[1:] + res.upper_segments[1:3]:
            a, c = seg.solution.slope, seg.solution.intercept
            expect = integration_constant(PAPER_FORCE, a, c, seg.t_start, 2.0)
            assert seg.constant == pytest.approx(expect, rel=1e-12)


# -- particular solution, closed vs numerical ----------------------------------------


@pytest.mark.parametrize("seed", range(12))
def test_particular_solution_solves_the_ode(seed):
    rng = np.random.default_rng(seed)
    p = Polynomial(rng.normal(size=rng.integers(1, 6)))
    a, c, m = rng.uniform(0.2, 8), rng.normal(), rng.uniform(0.1, 10)
    q = particular_solution(p, a, c, m)
    residual = m * q.deriv() + a * q - (p - c)
    scale = max(np.abs(a * q.coef).max(), np.abs(p.coef).max(), 1.0)  # cancellation level
    np.testing.assert_allclose(residual.coef, 0.0, atol=1e-13 * scale)


@pytest.mark.parametrize("seed", range(10))
def test_closed_form_matches_numerical(seed):
    rng = np.random.default_rng(100 + seed)
    n = rng.integers(1, 5)
    p = Polynomial(rng.normal(size=n) * np.array([1, 0.5, 0.2, 0.05])[:n])
    a, c, m = rng.uniform(0.3, 6), rng.normal(), rng.uniform(0.2, 5)
    t0, y0 = rng.uniform(-1, 1), rng.normal()
    t = np.linspace(t0, t0 + 3, 31)
    closed = linear_solution(p, a, c, t0, y0, mass=m)
    numeric = linear_solution(p, a, c, t0, y0, mass=m, t_end=t[-1], method="numerical")
    assert closed.is_closed_form and not numeric.is_closed_form
    np.testing.assert_allclose(closed(t), numeric(t), atol=1e-9, rtol=0)
    assert closed(t0) == pytest.approx(y0, abs=1e-13)


def test_closed_form_matches_numerical_with_switching():
    t = np.linspace(0, 4, 81)
    closed = quiet(subinterval_bounds, SQUARE, [1.2, 2, 4], PAPER_FORCE, t, 4.0,
                   extrapolate=True)
    numeric = quiet(subinterval_bounds, SQUARE, [1.2, 2, 4], lambda s: s * s + 1, t, 4.0,
                    extrapolate=True)
    np.testing.assert_allclose(numeric.lower, closed.lower, atol=1e-9, rtol=0)
    np.testing.assert_allclose(numeric.upper, closed.upper, atol=1e-9, rtol=0)
    np.testing.assert_allclose(numeric.lower_switch_times, closed.lower_switch_times, atol=1e-9)
    np.testing.assert_allclose(numeric.upper_switch_times, closed.upper_switch_times, atol=1e-9)


def test_crossings_bracket_every_root():
    # y = c e^{-t} + cubic: compare with the sign changes on a very fine grid
    rng = np.random.default_rng(7)
    for _ in range(20):
        sol = LinearSolution(1.0, 0.0, 1.0, 0.0, rng.normal(),
                             Polynomial(rng.normal(size=4) * [1, 3, 2, 0.4]))
        t = np.linspace(0, 6, 600_001)
        g = sol(t) - 0.3
        expected = t[1:][np.sign(g[1:]) != np.sign(g[:-1])]
        found = sol.crossings(0.3, 6.0)
        assert len(found) == len(expected)
        np.testing.assert_allclose([r for r, _ in found], expected, atol=2e-5)
        for r, direction in found:
            assert sol(r + 1e-6) - 0.3 == pytest.approx(0, abs=1e-4)
            assert np.sign(sol(r + 1e-4) - sol(r - 1e-4)) == direction


def test_a_touch_of_the_level_is_not_a_crossing():
    # y = 2 + (t - 1)^2 (m = a = 1, c = 0, T = 1 + t^2) touches 2 at t = 1 and stays
    # above: the sign of y - 2 does not change there, so a caller must not switch
    sol = linear_solution(Polynomial([1.0, 0.0, 1.0]), 1.0, 0.0, 0.0, 3.0)
    assert sol(1.0) == pytest.approx(2.0, abs=1e-14)
    assert sol.crossings(2.0, 3.0) == []
    # reaching the level at the end of the span still counts: what follows is unknown
    assert sol.crossings(2.0, 1.0) == [(1.0, -1)]
    down, up = sol.crossings(2.5, 3.0)
    assert down == (pytest.approx(1 - 0.5**0.5), -1) and up == (pytest.approx(1 + 0.5**0.5), 1)


# -- the band (1.17) -----------------------------------------------------------------


@pytest.mark.parametrize("mass", [0.5, 1.0, 7.0])
def test_band_is_eq_1_17_and_tends_to_b_minus_B_over_a(mass):
    lin = linearize(PowerLaw(0.8, 2.6), 1.0, 3.0)
    t = np.linspace(0.0, 60.0 * mass, 400)
    force = lambda s: 0.8 * 2.0**2.6 * (1 + 0.05 * math.sin(s))  # noqa: E731
    res = quiet(bounding_solutions, lin, force, t, 2.0, mass=mass, extrapolate=True)
    np.testing.assert_allclose(res.band, lin.band(t, 0.0, mass), atol=1e-13)
    # for one interval from a common t0 the band is the actual gap Y - y, eq. (1.16)
    np.testing.assert_allclose(res.difference, res.band, atol=1e-8)
    assert res.band[-1] == pytest.approx(lin.speed_band, rel=1e-12)
    assert lin.speed_band == pytest.approx(
        (lin.secant_intercept - lin.tangent_intercept) / lin.slope)
    np.testing.assert_allclose(res.estimate, res.lower + res.band / 2)
    np.testing.assert_allclose(res.beta_percent, res.band / 2 / res.estimate * 100)


def test_band_uses_the_earliest_entry_into_the_sub_interval():
    # Tables 2.3/2.4: t0 of 2Δ2 is the secant's crossing, of 2Δ3 the tangent's
    t = np.array([0.5, 1.0, 2.5, 3.0])
    res = quiet(subinterval_bounds, SQUARE, [1.2, 2, 4], PAPER_FORCE, t, 4.0,
                extrapolate=True)
    (s_dn, s_up), (t_dn, t_up) = res.lower_switch_times, res.upper_switch_times
    lo, hi = res.linearizations
    np.testing.assert_allclose(res.band[:2], lo.band(t[:2], s_dn), atol=1e-14)
    np.testing.assert_allclose(res.band[2:], hi.band(t[2:], t_up), atol=1e-14)
    assert t_up < s_up and s_dn < t_dn


# -- the comparison principle ---------------------------------------------------------


def _random_case(rng, callable_force):
    curve = PowerLaw(rng.uniform(0.3, 3.0), rng.uniform(1.2, 3.5))
    u_a = rng.uniform(0.3, 2.0)
    u_b = u_a + rng.uniform(0.5, 3.0)
    mass = rng.uniform(0.3, 5.0)
    y0 = rng.uniform(u_a, u_b)
    r_mid = float(curve(rng.uniform(u_a, u_b)))
    if callable_force:
        amp, w, phase = rng.uniform(0, 0.4), rng.uniform(0.2, 3), rng.uniform(0, 6)
        force = lambda s: r_mid * (1 + amp * math.sin(w * s + phase))  # noqa: E731
    else:
        force = Polynomial([r_mid, rng.normal() * 0.2 * r_mid, rng.normal() * 0.05 * r_mid])
    horizon = 4.0 * mass / linearize(curve, u_a, u_b).slope + 1.0
    return curve, u_a, u_b, mass, y0, force, np.linspace(0, horizon, 61)


def _assert_enclosed(res, exact, tol=1e-8):
    lo, up = np.isfinite(res.lower), np.isfinite(res.upper)
    assert np.all(res.lower[lo] <= exact[lo] + tol), np.max(res.lower[lo] - exact[lo])
    assert np.all(exact[up] <= res.upper[up] + tol), np.max(exact[up] - res.upper[up])
    both = lo & up
    assert np.all(res.lower[both] <= res.upper[both] + tol)


@pytest.mark.parametrize("callable_force", [False, True], ids=["polynomial", "callable"])
def test_comparison_principle_single_interval(callable_force):
    rng = np.random.default_rng(2013 + callable_force)
    for _ in range(25 if not callable_force else 10):
        curve, u_a, u_b, mass, y0, force, t = _random_case(rng, callable_force)
        lin = linearize(curve, u_a, u_b)
        res = quiet(bounding_solutions, lin, force, t, y0, mass=mass)
        exact = exact_speed(curve, force, t, y0, mass)
        _assert_enclosed(res, exact)
        # NaN exactly after the recorded exits, never before
        for vals, exits in ((res.lower, exit_times(res, "lower")),
                            (res.upper, exit_times(res, "upper"))):
            if exits:
                assert np.all(np.isnan(vals[t > exits[0]]))
                assert np.all(np.isfinite(vals[t < exits[0]]))
            else:
                assert np.all(np.isfinite(vals))


@pytest.mark.parametrize("callable_force", [False, True], ids=["polynomial", "callable"])
def test_comparison_principle_sub_intervals(callable_force):
    rng = np.random.default_rng(77 + callable_force)
    switched = 0
    for _ in range(25 if not callable_force else 8):
        curve, u_a, u_b, mass, y0, force, t = _random_case(rng, callable_force)
        inner = np.sort(rng.uniform(u_a, u_b, size=rng.integers(1, 4)))
        bp = np.concatenate([[u_a], inner, [u_b]])
        res = quiet(subinterval_bounds, curve, bp, force, t, y0, mass=mass)
        exact = exact_speed(curve, force, t, y0, mass)
        _assert_enclosed(res, exact)
        switched += len(res.lower_switch_times) + len(res.upper_switch_times)
        for segs in (res.lower_segments, res.upper_segments):
            for prev, seg in zip(segs[:-1], segs[1:], strict=True):
                # continuous at each switch, and the switch happens on a breakpoint
                assert prev.t_stop == seg.t_start
                y_prev, y_next = float(prev(seg.t_start)), float(seg(seg.t_start))
                assert y_prev == pytest.approx(y_next, abs=1e-9)
                assert np.min(np.abs(bp - y_next)) < 1e-9
    assert switched > 10  # the random cases do exercise switching


def test_sub_intervals_tighter_than_single_interval():
    t = np.linspace(0, 3.5, 71)
    one = quiet(bounding_solutions, linearize(SQUARE, 1, 4), PAPER_FORCE, t, 4.0)
    sub = quiet(subinterval_bounds, SQUARE, [1.2, 2, 4], PAPER_FORCE, t, 4.0)
    exact = exact_speed(SQUARE, PAPER_FORCE, t, 4.0)
    _assert_enclosed(sub, exact)
    assert np.all(sub.difference <= one.difference + 1e-12)
    assert np.max(sub.difference) < 0.17 < np.max(one.difference)


def test_paper_trajectory_falls_and_rises_through_the_sub_intervals():
    res = quiet(subinterval_bounds, SQUARE, [1.2, 2, 4], PAPER_FORCE, [4.0], 4.0,
                extrapolate=True)
    assert [s.index for s in res.lower_segments] == [1, 0, 1]  # [2,4] -> [1.2,2] -> [2,4]
    assert [s.index for s in res.upper_segments] == [1, 0, 1, 1]
    assert [s.kind for s in res.upper_segments][-1] == "outside"  # Y > 4 after 3.90 s
    np.testing.assert_allclose(res.lower_switch_times, [0.269766, 2.012910], atol=1e-5)
    np.testing.assert_allclose(res.upper_switch_times, [0.328201, 1.964085], atol=1e-5)
    assert exit_times(res, "upper")[0] == pytest.approx(3.9046, abs=1e-4)
    assert exit_times(res, "lower") == ()


# -- exits and sliding -----------------------------------------------------------------


def test_exit_is_reported_and_not_extrapolated():
    lin = linearize(SQUARE, 1.0, 4.0)
    t = np.linspace(0, 4, 41)
    with pytest.warns(DomainWarning, match=r"upper bound left the range \[1.0, 4.0\] m/s"):
        res = bounding_solutions(lin, PAPER_FORCE, t, 4.0)
    assert res.left_range and len(res.exits) == 1
    (leave,) = res.exits
    assert (leave.scenario, leave.trajectory, leave.speed) == (0, "upper", 4.0)
    t_exit = leave.time
    assert float(res.upper_segments[0](t_exit)) == pytest.approx(4.0, abs=1e-12)
    assert np.all(np.isnan(res.upper[t > t_exit])) and np.all(np.isfinite(res.lower))
    assert not np.any(res.valid[t > t_exit]) and np.all(res.valid[t < t_exit])
    with pytest.warns(DomainWarning, match="continue with the edge lines"):
        ext = bounding_solutions(lin, PAPER_FORCE, t, 4.0, extrapolate=True)
    assert ext.exits == res.exits
    np.testing.assert_allclose(ext.upper, linear_solution(PAPER_FORCE, 5, -6.25, 0, 4)(t),
                               atol=1e-12)


def test_extrapolated_bound_re_enters():
    # force drops: Y leaves [1, 2] through the top? no - through the bottom, then returns
    lin = linearize(SQUARE, 1.0, 2.0)
    force = Polynomial([2.25, -3.0, 1.0])  # 2.25 at t=0, minimum 0 at t=1.5, then rises
    t = np.linspace(0, 4, 81)
    res = quiet(bounding_solutions, lin, force, t, 1.5, extrapolate=True)
    kinds = [s.kind for s in res.lower_segments]
    assert kinds[:3] == ["inside", "outside", "inside"]
    assert len(exit_times(res, "lower")) >= 1
    # out through the bottom (1 m/s), back in, out through the top (2 m/s) as T grows;
    # the lower bound's exits first, each bound's in time order
    assert [(e.trajectory, e.speed) for e in res.exits] == [
        ("lower", 1.0), ("lower", 2.0), ("upper", 1.0), ("upper", 2.0)]
    for which in ("lower", "upper"):
        times = exit_times(res, which)
        assert list(times) == sorted(times)
        assert res.lower_segments[1].t_start == exit_times(res, "lower")[0]


def test_u0_on_edge_moving_out_exits_at_t0():
    lin = linearize(SQUARE, 1.0, 4.0)
    with pytest.warns(DomainWarning):
        res = bounding_solutions(lin, 100.0, [0.0, 0.1], 4.0)
    assert res.exits == (DomainExit(0, "lower", 0.0, 4.0), DomainExit(0, "upper", 0.0, 4.0))
    assert np.all(np.isnan(res.lower)) and np.all(np.isnan(res.upper))


def test_u0_on_interior_breakpoint():
    t = np.linspace(0, 2, 11)
    res = subinterval_bounds(SQUARE, [1, 2, 3], 1.0, t, 2.0)  # falls towards 1
    assert res.lower_segments[0].index == 0 and res.upper_segments[0].index == 0
    res = subinterval_bounds(SQUARE, [1, 2, 3], 8.0, t, 2.0)  # rises towards sqrt 8
    assert res.lower_segments[0].index == 1 and res.upper_segments[0].index == 1


@pytest.mark.parametrize("kind", ["polynomial", "callable"])
def test_sliding_mode_on_a_tangent_jump(kind):
    # [0.5, 3] has a far larger band than [3, 3.2]: at 3 m/s the lower interval's tangent
    # is 7.4375 N and the upper one's 8.99 N. With 7.4375 < F < 8.99 both push Y onto 3.
    bp = [0.5, 3.0, 3.2]
    lo, hi = linearize(SQUARE, 0.5, 3.0), linearize(SQUARE, 3.0, 3.2)
    assert lo.tangent(3.0) == pytest.approx(7.4375) and hi.tangent(3.0) == pytest.approx(8.99)
    force = Polynomial([8.5, -1.0]) if kind == "polynomial" else (lambda s: 8.5 - s)
    t = np.linspace(0, 3, 301)
    res = subinterval_bounds(SQUARE, bp, force, t, 3.1)
    kinds = [s.kind for s in res.upper_segments]
    assert kinds == ["inside", "sliding", "inside"]
    slide = res.upper_segments[1]
    assert slide.hold_speed == 3.0
    assert slide.t_stop == pytest.approx(8.5 - 7.4375, abs=1e-9)  # F drops below 7.4375
    held = (t > slide.t_start) & (t < slide.t_stop)
    assert np.all(res.upper[held] == 3.0)
    _assert_enclosed(res, exact_speed(SQUARE, force, t, 3.1))


# -- inputs ---------------------------------------------------------------------------


def test_as_thrust_accepts_polynomials_numbers_and_callables():
    assert as_thrust(Polynomial([1, 0, 1])) == Polynomial([1, 0, 1])
    assert as_thrust(np.poly1d([1, 0, 1])) == Polynomial([1, 0, 1])
    assert as_thrust(3.0) == Polynomial([3.0])
    assert as_thrust(2) == Polynomial([2.0])
    assert as_thrust(np.float64(3.0)) == Polynomial([3.0])
    assert as_thrust(np.array(3.0)) == Polynomial([3.0])  # a 0-d array is a number
    # 1 + 2 x' with x' = x - 1 mapping the domain [0, 2] to the window [-1, 1]
    assert as_thrust(Polynomial([1, 2], domain=[0, 2])) == Polynomial([-1, 2])

    def f(s):
        return s

    assert as_thrust(f) is f


def test_result_is_immutable():
    res = bounding_solutions(linearize(SQUARE, 1, 4), PAPER_FORCE, [0.5, 1.0], 4.0)
    assert isinstance(res, BoundsResult)
    with pytest.raises(ValueError, match="read-only"):
        res.lower[0] = 0.0
    with pytest.raises(AttributeError):
        res.mass = 2.0


LIN = linearize(SQUARE, 1.0, 4.0)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: bounding_solutions(LIN, "t**2", [1], 2.0),
         "thrust must be a numpy.polynomial.Polynomial, a number or a callable T.t. .N., "
         "got 't..2'"),
        (lambda: bounding_solutions(LIN, Polynomial([1, np.nan]), [1], 2.0),
         "thrust coefficients must be finite"),
        (lambda: bounding_solutions(LIN, np.nan, [1], 2.0), "thrust must be finite"),
        (lambda: bounding_solutions(LIN, [[1, 2]], [1], 2.0), r"got a list of shape \(1, 2\)"),
        (lambda: bounding_solutions(LIN, 1.0, [1], 2.0, method="euler"),
         "method must be 'auto', 'closed' or 'numerical', got 'euler'"),
        (lambda: bounding_solutions(LIN, math.cos, [1], 2.0, method="closed"),
         "method='closed' needs a polynomial thrust"),
        (lambda: bounding_solutions(LIN, 1.0, [-1.0], 2.0), r"t must be >= t0 = 0.0 s"),
        (lambda: bounding_solutions(LIN, 1.0, [[1.0]], 2.0), "scalar or 1-D array"),
        (lambda: bounding_solutions(LIN, 1.0, [], 2.0), "at least one time"),
        (lambda: bounding_solutions(LIN, 1.0, [1], 5.0),
         r"u0 = 5.0 m/s is outside the range \[1.0, 4.0\]"),
        (lambda: bounding_solutions(LIN, 1.0, [1], [2.0, 3.0]),
         r"u0 must be one initial speed \[m/s\], got an array of shape \(2,\)"),
        (lambda: bounding_solutions(LIN, 1.0, [1], 2.0, mass=0.0), "mass must be finite and > 0"),
        (lambda: bounding_solutions(LIN, 1.0, [1], 2.0, rtol=-1.0), "rtol must be finite"),
        (lambda: bounding_solutions(LIN, 1.0, [1], 2.0, extrapolate="yes"),
         "extrapolate must be True or False"),
        (lambda: bounding_solutions((5.0, -4.0), 1.0, [1], 2.0),
         "linearization must be a Linearization"),
        (lambda: bounding_solutions(LIN, lambda s: math.nan, [1], 2.0),
         r"thrust returned a non-finite value at t = 0.0 s: \[nan\] \[N\] \('<lambda>'\)"),
        (lambda: bounding_solutions(LIN, lambda s: "x", [1], 2.0),
         r"thrust returned 'x' at t = 0.0 s, not a number \[N\] \('<lambda>'\)"),
        (lambda: subinterval_bounds(SQUARE, [1, 3, 2], 1.0, [1], 2.0),
         r"breakpoints must be strictly increasing, but breakpoints\[2\] = 2.0 follows"),
        (lambda: subinterval_bounds(SQUARE, [1], 1.0, [1], 2.0), "at least 2 speeds"),
        (lambda: track_bounds([LIN, linearize(SQUARE, 5, 6)], 1.0, [1], 2.0),
         "must be contiguous, but sub-interval 0 ends at 4.0 m/s"),
        (lambda: track_bounds([], 1.0, [1], 2.0), "non-empty sequence of Linearization"),
        (lambda: track_bounds([Linearization(1, 4, 5, -6.25, -4, 2.5, -6.25, -4)], 1.0, [1], 2),
         "linearization 0 must have slope > 0, upper_intercept >= lower_intercept"),
        (lambda: linear_solution(math.cos, 1.0, 0.0, 0.0, 1.0), "needs t_end"),
        (lambda: linear_solution(1.0, 0.0, 0.0, 0.0, 1.0), "slope must be > 0"),
        (lambda: particular_solution(math.cos, 1.0, 0.0),
         "particular_solution needs a polynomial thrust"),
        (lambda: linear_solution(math.cos, 1, 0, 0, 1, t_end=1).crossings(0.5, 1.0),
         "needs a closed-form"),
        (lambda: linear_solution(1.0, 1, 0, 1.0, 1).crossings(0.5, 0.0),
         "t_end must be >= t_start = 1.0"),
    ],
)
def test_bad_inputs_raise_parameter_error(call, match):
    with pytest.raises(ParameterError, match=match):
        call()


def test_numerical_solution_refuses_times_outside_its_span():
    sol = linear_solution(math.cos, 1.0, 0.0, 0.0, 1.0, t_end=2.0)
    assert np.isfinite(sol(np.array([0.0, 1.0, 2.0]))).all()
    with pytest.raises(DomainError, match=r"covers \[0.0, 2.0\] s only"):
        sol(3.0)


def test_numerical_solution_is_one_solution_whatever_times_are_asked():
    sol = linear_solution(math.cos, 1.3, 0.2, 0.0, 1.0, mass=2.0, t_end=5.0)
    t = np.linspace(0.0, 5.0, 101)
    every = sol(t)
    np.testing.assert_array_equal(sol(t[3::7]), every[3::7])
    np.testing.assert_array_equal(sol(t[::-1]), every[::-1])
    assert sol(2.5) == every[50]
    # and it is the linear ODE's solution, against a tight reference
    ref = solve_ivp(lambda s, y: [(math.cos(s) - 1.3 * y[0] - 0.2) / 2.0], (0.0, 5.0), [1.0],
                    method="DOP853", rtol=1e-13, atol=1e-14, t_eval=t)
    np.testing.assert_allclose(every, ref.y[0], atol=1e-10, rtol=0)


def test_numerical_sub_interval_switch_is_where_the_bound_crosses_the_node():
    # a callable thrust is solved numerically; its switch time is the crossing of the
    # node by the linear solution, found against a tight reference
    t = np.linspace(0.0, 4.0, 41)
    res = quiet(subinterval_bounds, SQUARE, [1.2, 2, 4], lambda s: s * s + 1, t, 4.0,
                extrapolate=True)
    seg = res.lower_segments[0]
    a, c, m = seg.solution.slope, seg.solution.intercept, seg.solution.mass

    def cross(s, y):
        return y[0] - 2.0

    cross.terminal = True
    ref = solve_ivp(lambda s, y: [(s * s + 1 - a * y[0] - c) / m], (0.0, 4.0), [4.0],
                    method="DOP853", rtol=1e-13, atol=1e-14, events=cross)
    assert res.lower_switch_times[0] == pytest.approx(float(ref.t_events[0][0]), abs=1e-9)
    assert seg(seg.t_stop) == pytest.approx(2.0, abs=1e-9)


def _wavy_thrust(seed):
    """A smooth non-polynomial thrust T(t) [N] that drives the paper's ship across its nodes."""
    rng = np.random.default_rng(seed)
    base, amp = rng.uniform(4.0, 7.0), rng.uniform(1.0, 2.5)  # u = sqrt(T) in about [1, 3.2]
    w, phase = rng.uniform(1.5, 4.0), rng.uniform(0, 2 * np.pi)
    return lambda s: base + amp * math.sin(w * s + phase) + 0.5 * math.cos(3.1 * s)


@pytest.mark.parametrize("seed", range(6))
def test_numerical_bounds_of_a_non_polynomial_thrust_against_tight_references(seed):
    # the engine's bounding solutions for a callable thrust: every segment is its line's
    # solution, every switch is its crossing of the node, and the bounds enclose the
    # exact non-linear speed up to the first exit (solve_ivp, rtol 1e-13 and 1e-10)
    thrust = _wavy_thrust(seed)
    nodes = [1.0, 1.6, 2.2, 2.8, 3.4]
    t = np.linspace(0.0, 6.0, 241)
    res = quiet(subinterval_bounds, SQUARE, nodes, thrust, t, 2.0, mass=0.7)
    switched = 0
    for seg in res.lower_segments + res.upper_segments:
        if seg.solution is None:  # sliding on a node
            continue
        sol = seg.solution
        assert not sol.is_closed_form
        span = np.linspace(seg.t_start, seg.t_stop, 25)
        a, c, m = sol.slope, sol.intercept, sol.mass
        ref = solve_ivp(lambda s, y, a=a, c=c, m=m: [(thrust(s) - a * y[0] - c) / m],
                        (seg.t_start, seg.t_stop), [sol.y_start], method="DOP853", rtol=1e-13,
                        atol=1e-14, t_eval=span)
        # measured: at most 1e-10 m/s over these seeds (solve_ivp's own was 4e-9)
        np.testing.assert_allclose(seg(span), ref.y[0], atol=5e-10, rtol=0)
        if seg.t_stop < t[-1]:  # it ended where it crossed a node (or left the range)
            assert min(abs(seg(seg.t_stop) - p) for p in nodes) < 1e-9
            switched += 1
    assert switched >= 2  # the thrust does drive the bounds across nodes
    exact = exact_speed(SQUARE, thrust, t, 2.0, mass=0.7)
    ok = res.valid
    assert ok.sum() > 120
    assert np.all(res.lower[ok] <= exact[ok] + 1e-9)
    assert np.all(exact[ok] <= res.upper[ok] + 1e-9)


def test_numerical_solution_at_the_tracked_times_is_its_rerun_anywhere():
    # a segment keeps the speeds its run wrote at the result's times; asked elsewhere it
    # runs again, and both give the same bits where they meet
    t = np.linspace(0.0, 4.0, 41)
    res = quiet(subinterval_bounds, SQUARE, [1.2, 2, 4], lambda s: s * s + 1, t, 4.0)
    seg = res.lower_segments[-1]
    inside = t[(t >= seg.t_start) & (t <= seg.t_stop)]
    mixed = np.concatenate([inside[::3], [0.5 * (inside[0] + inside[1])]])
    again = seg(mixed)
    np.testing.assert_array_equal(again[:-1], res.lower[np.isin(t, inside[::3])])
    with pytest.raises(DomainError, match="covers"):
        seg.solution.ode(np.array([seg.solution.ode.t_end + 1.0]))


def _module_level_thrust(s):
    """A module-level thrust: it pickles by name."""
    return 2.0 + np.sin(s)


@pytest.mark.parametrize("how", ["module-level", "lambda", "lambda without cloudpickle",
                                 "lambda by cloudpickle"])
def test_a_numerical_result_pickles_and_says_what_it_lost(how, monkeypatch):
    # a lambda thrust does not pickle by the standard library: it goes as cloudpickle's
    # bytes where cloudpickle is installed; without it, the result still pickles, with
    # the speeds at its kept times, and asking it for other times says why it cannot
    import pickle
    import sys

    cloudpickle = pytest.importorskip("cloudpickle")
    thrust = _module_level_thrust if how == "module-level" else (lambda s: 2.0 + np.sin(s))
    t = np.linspace(0.0, 4.0, 41)
    res = quiet(subinterval_bounds, SQUARE, [1.2, 2, 4], thrust, t, 4.0)
    if how == "lambda without cloudpickle":
        monkeypatch.setitem(sys.modules, "cloudpickle", None)  # its import now fails
    pickler = cloudpickle if how == "lambda by cloudpickle" else pickle
    back = pickle.loads(pickler.dumps(res))
    np.testing.assert_array_equal(back.lower, res.lower)
    np.testing.assert_array_equal(back.upper, res.upper)
    seg, again = res.lower_segments[-1], back.lower_segments[-1]
    kept = t[(t >= seg.t_start) & (t <= seg.t_stop)]
    np.testing.assert_array_equal(again(kept), seg(kept))
    between = np.array([0.5 * (kept[0] + kept[1])])
    if how == "lambda without cloudpickle":
        with pytest.raises(ParameterError, match="unpickled without its thrust"):
            again(between)
    else:
        np.testing.assert_array_equal(again(between), seg(between))


def test_an_extrapolated_numerical_bound_carries_on_past_its_runs_wall():
    # a bound driven far below the range (extrapolate=True) reaches the numerical run's
    # finite wall and carries on in a new segment, as the closed form does in one
    t = np.linspace(0.0, 3.0, 31)
    closed = quiet(subinterval_bounds, SQUARE, [1.2, 2, 4], Polynomial([-1e5, 0, -1e4]), t,
                   3.0, extrapolate=True)
    numeric = quiet(subinterval_bounds, SQUARE, [1.2, 2, 4], lambda s: -1e5 - 1e4 * s * s, t,
                    3.0, extrapolate=True)
    assert closed.lower[-1] < -1e4  # far beyond the wall of the first outside segment
    kinds = [s.kind for s in numeric.lower_segments]
    assert kinds.count("outside") >= 3 and [s.kind for s in closed.lower_segments].count(
        "outside") == 1
    np.testing.assert_allclose(numeric.lower, closed.lower, rtol=1e-10)
    np.testing.assert_allclose(numeric.upper, closed.upper, rtol=1e-10)
    assert len(numeric.exits) == len(closed.exits)
    np.testing.assert_allclose([e.time for e in numeric.exits],
                               [e.time for e in closed.exits], atol=1e-9)


def test_a_pulse_at_steady_state_is_not_stepped_over():
    # at its line's equilibrium a bound's error estimate is zero and its steps would
    # grow past a short pulse; the default max_step (the line's time constant) samples
    # the thrust often enough that the bounds still enclose the exact speed
    lin = linearize(SQUARE, 1.0, 4.0)  # tangent at 2.5 m/s: u0 = 2.5 is its equilibrium
    pulse = lambda s: 9.0 if 2.0 <= s < 2.3 else 6.25  # noqa: E731
    t = np.linspace(0.0, 5.0, 51)
    exact = solve_ivp(lambda s, y: [pulse(s) - y[0] ** 2], (0.0, 5.0), [2.5], method="DOP853",
                      rtol=1e-12, atol=1e-14, t_eval=t, max_step=0.01).y[0]
    for kwargs in ({}, {"time_breakpoints": [2.0, 2.3]}):
        res = bounding_solutions(lin, pulse, t, 2.5, **kwargs)
        assert res.valid.all()
        assert np.all(res.lower <= exact + 1e-9) and np.all(exact <= res.upper + 1e-9)
        assert res.upper[23] > 2.9  # it did see the pulse (2.5 before it)


def test_declared_jumps_of_the_thrust_are_integrated_to_the_tolerance():
    # T jumps from 5 to 1 N at t = 1.3 s: the exact linear solution is two exponentials.
    # Declared, no step straddles the jump
    a, c, m = 2.0, 0.5, 1.5
    jump = lambda s: 5.0 if s < 1.3 else 1.0  # noqa: E731
    t = np.linspace(0.0, 3.0, 61)

    def exact(s, y0=0.2):
        y13 = (5.0 - c) / a + (y0 - (5.0 - c) / a) * math.exp(-a * 1.3 / m)
        first = (5.0 - c) / a + (y0 - (5.0 - c) / a) * np.exp(-a * s / m)
        second = (1.0 - c) / a + (y13 - (1.0 - c) / a) * np.exp(-a * (s - 1.3) / m)
        return np.where(s < 1.3, first, second)

    declared = linear_solution(jump, a, c, 0.0, 0.2, mass=m, t_end=3.0, time_breakpoints=[1.3])
    # measured: 5.9e-12 m/s declared, 2.4e-10 undeclared (a step straddles the jump)
    np.testing.assert_allclose(declared(t), exact(t), atol=3e-11, rtol=0)
    with pytest.raises(ParameterError, match="time_breakpoints must be a 1-D array"):
        linear_solution(jump, a, c, 0.0, 0.2, t_end=3.0, time_breakpoints=[[1.3]])


def test_numerical_bounds_name_the_callable_and_max_step_in_their_errors():
    def boom(s):
        raise RuntimeError("no thrust table")

    with pytest.raises(ParameterError, match=r"thrust 'boom' raised RuntimeError: no thrust "
                                             r"table at t = 0\.0 s"):
        subinterval_bounds(SQUARE, [1.2, 2, 4], boom, [1.0], 2.0)  # u0 on a breakpoint
    with pytest.raises(ParameterError, match=r"max_step = 1e-07 s would need more than"):
        linear_solution(math.cos, 2.0, 1.0, 0.0, 1.0, t_end=2.0, max_step=1e-7)
    # one number as a 1-element array is one number; a far start keeps its range
    assert linear_solution(lambda s: np.array([3.0]), 2.0, 1.0, 0.0, 1.0, t_end=2.0)(1.0) == 1.0
    far = linear_solution(lambda s: 3.0, 2.0, 1.0, 0.0, 1e16, t_end=2.0)
    assert far(2.0) == pytest.approx(1e16 * math.exp(-4.0), rel=1e-9)


def test_a_thrust_of_time_with_state_is_refused_as_in_simulate():
    # a maintainer's note: simulate probed a callable for state, these bounds did not; a
    # call counter gave a plausible, wrong solution (the engine retries rejected steps)
    calls = {"n": 0}

    def counter(s):
        calls["n"] += 1
        return 10.0 + calls["n"] % 7

    rng = np.random.default_rng(0)
    lin = linearize(SQUARE, 1.0, 4.0)
    match = r"thrust callable '(counter|<lambda>)' is not a function of t alone: it gave"
    for run in (lambda: bounding_solutions(lin, counter, [0.5, 5.0], u0=2.0),
                lambda: subinterval_bounds(SQUARE, [1, 2, 4], counter, [5.0], 2.0),
                lambda: linear_solution(counter, 2.0, -1.0, 0.0, 2.0, t_end=5.0),
                lambda: bounding_solutions(lin, lambda s: 10.0 + rng.normal(), [5.0], 2.0)):
        with pytest.raises(ParameterError, match=match):
            run()
    # a pure thrust runs, and a polynomial's closed forms call nothing
    pure = bounding_solutions(lin, lambda s: 10.0 + math.sin(s), [0.5, 5.0], u0=2.0)
    assert np.all(pure.lower <= pure.upper)
    assert bounding_solutions(lin, Polynomial([1, 0, 1]), [0.5], u0=4.0).rigour == ""


def test_run_lines_stops_a_python_callables_trajectory_at_its_first_exit():
    from types import SimpleNamespace

    from fuzzyship.blend import BlendTable
    from fuzzyship.engine import OUT_ALL, RESULT_FIELDS
    from fuzzyship.programme import python_drive
    from fuzzyship.simulate import run_lines
    from fuzzyship.uncertainty import parameter_rows

    # m du/dt = 3 - 2u - (-1): to u = 2, on a plant of just what run_lines needs
    plant = SimpleNamespace(table=BlendTable.line(2.0, -1.0, (0.0, 1.0)), total_mass=1.0,
                            atol=1e-12, first_step=0.05)
    drive = python_drive(lambda s, u: 3.0, None, "thrust")
    t = np.linspace(0.0, 3.0, 31)
    args = (plant, drive, t, np.array([0.0]), (0,))
    kw = dict(rtol=1e-10, rows=parameter_rows(1.0), mode=OUT_ALL, hold=True)
    stopped, _, res = run_lines(*args, **kw, stop_at_exit=True)
    held, _, _ = run_lines(*args, **kw)
    crossing = math.log(2.0) / 2.0  # 2 - 2 exp(-2 t) = 1
    assert res[0, 0, RESULT_FIELDS.index("exit_time")] == pytest.approx(crossing, abs=1e-10)
    assert res[0, 0, RESULT_FIELDS.index("final")] == 1.0  # the end it crossed
    before = t < crossing
    np.testing.assert_array_equal(stopped[0, 0, before], held[0, 0, before])
    assert np.all(np.isnan(stopped[0, 0, ~before])) and np.all(held[0, 0, ~before] == 1.0)
    with pytest.raises(ParameterError, match="stop_at_exit needs hold=True"):
        run_lines(*args, **{**kw, "hold": False}, stop_at_exit=True)


# -- the vocabulary of fuzzyship.simulate: thrust, u0, exits ---------------------------


def test_exits_are_simulates_domain_exit_records():
    from fuzzyship.simulate import DomainExit as SimulateDomainExit

    assert DomainExit is SimulateDomainExit  # one record, in fuzzyship.errors
    names = [f.name for f in dataclasses.fields(DomainExit)]
    assert names == ["scenario", "trajectory", "time", "speed"]
    res = quiet(subinterval_bounds, SQUARE, [1.2, 2, 4], PAPER_FORCE, [4.0], u0=4.0)
    (leave,) = res.exits
    assert isinstance(leave, DomainExit) and leave.trajectory == "upper"
    assert leave.scenario == 0 and leave.speed == 4.0
    assert leave.time == pytest.approx(3.9046, abs=1e-4)
    assert res.left_range and not res.valid[0]  # t = 4 s is after the exit


def test_keywords_are_those_of_simulate():
    res = bounding_solutions(linearization=LIN, thrust=PAPER_FORCE, t=[0.5], u0=4.0)
    assert res.lower_constants[0] == pytest.approx(2.984, abs=1e-12)
    sol = linear_solution(thrust=PAPER_FORCE, slope=5.0, intercept=-4.0, t0=0.0, u0=4.0)
    assert sol.constant == pytest.approx(2.984, abs=1e-12)
    assert integration_constant(PAPER_FORCE, 5.0, -4.0, t0=0.0, u0=4.0) == pytest.approx(2.984)
    assert particular_solution(thrust=PAPER_FORCE, slope=5.0, intercept=-4.0) == \
        particular_solution(PAPER_FORCE, 5.0, -4.0)
    for func in (bounding_solutions, subinterval_bounds, track_bounds):
        params = inspect.signature(func).parameters
        assert "thrust" in params and "u0" in params, func.__name__
        assert "forcing" not in params and "initial_speed" not in params, func.__name__


T = np.linspace(0.0, 4.0, 41)


def _same(a, b):
    """Two BoundsResults hold the same numbers, segments and exits."""
    for name in ("t", "lower", "upper", "band", "estimate", "beta_percent", "difference"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.exits == b.exits

    def spans(segments):  # numerical solutions hold distinct (equal) solve_ivp objects
        return [(s.bound, s.index, s.kind, s.t_start, s.t_stop, s.visit_start, s.constant)
                for s in segments]

    assert spans(a.lower_segments) == spans(b.lower_segments)
    assert spans(a.upper_segments) == spans(b.upper_segments)


def _deprecations(record):
    """``{old: new}`` of the deprecated keywords in the recorded warnings."""
    out = {}
    for w in record:
        assert w.category is DeprecationWarning, w
        # attributed to the caller (this file), not to fuzzyship.bounds
        assert Path(w.filename).name == Path(__file__).name, w.filename
        m = re.fullmatch(r"\w+\((\w+)=\.\.\.\) is deprecated and will be removed in the next "
                         r"release; use (\w+)= \(the name fuzzyship\.simulate uses\)",
                         str(w.message))
        assert m, str(w.message)
        out[m[1]] = m[2]
    return out


@pytest.mark.parametrize(
    ("old", "new", "renamed"),
    [
        (lambda: bounding_solutions(LIN, forcing=PAPER_FORCE, t=T, u0=4.0),
         lambda: bounding_solutions(LIN, PAPER_FORCE, T, 4.0), {"forcing": "thrust"}),
        (lambda: bounding_solutions(LIN, PAPER_FORCE, T, initial_speed=4.0),
         lambda: bounding_solutions(LIN, PAPER_FORCE, T, 4.0), {"initial_speed": "u0"}),
        (lambda: subinterval_bounds(SQUARE, [1.2, 2, 4], forcing=PAPER_FORCE, t=T,
                                    initial_speed=4.0),
         lambda: subinterval_bounds(SQUARE, [1.2, 2, 4], PAPER_FORCE, T, 4.0),
         {"forcing": "thrust", "initial_speed": "u0"}),
        (lambda: track_bounds([LIN], forcing=lambda s: s * s + 1, t=T, initial_speed=4.0),
         lambda: track_bounds([LIN], lambda s: s * s + 1, T, 4.0),
         {"forcing": "thrust", "initial_speed": "u0"}),
        (lambda: track_bounds([LIN], forcing=PAPER_FORCE, t=T, initial_speed=4.0),
         lambda: track_bounds([LIN], PAPER_FORCE, T, 4.0),
         {"forcing": "thrust", "initial_speed": "u0"}),
    ],
    ids=["bounding_solutions-forcing", "bounding_solutions-initial_speed",
         "subinterval_bounds", "track_bounds-callable", "track_bounds-polynomial"],
)
def test_deprecated_keywords_warn_and_give_the_same_result(old, new, renamed):
    with pytest.warns(DeprecationWarning) as rec:
        got = quiet(old)
    assert _deprecations(rec) == renamed
    _same(got, quiet(new))


def test_deprecated_keywords_of_the_closed_form_helpers():
    with pytest.warns(DeprecationWarning, match=r"particular_solution\(forcing=...\) .* thrust="):
        q = particular_solution(forcing=PAPER_FORCE, slope=5.0, intercept=-4.0)
    assert q == particular_solution(PAPER_FORCE, 5.0, -4.0)
    with pytest.warns(DeprecationWarning, match=r"integration_constant\(y0=...\) .* use u0="):
        d = integration_constant(PAPER_FORCE, 5.0, -4.0, 0.0, y0=4.0)
    assert d == integration_constant(PAPER_FORCE, 5.0, -4.0, 0.0, 4.0)
    with pytest.warns(DeprecationWarning) as rec:
        sol = linear_solution(forcing=PAPER_FORCE, slope=5.0, intercept=-4.0, t0=0.0, y0=4.0)
    assert _deprecations(rec) == {"forcing": "thrust", "y0": "u0"}
    np.testing.assert_array_equal(sol(T), linear_solution(PAPER_FORCE, 5.0, -4.0, 0.0, 4.0)(T))


def test_deprecated_and_new_keyword_together_is_a_type_error():
    with pytest.raises(TypeError, match=r"got both forcing= \(deprecated\) and thrust="):
        bounding_solutions(LIN, t=T, u0=4.0, forcing=PAPER_FORCE, thrust=PAPER_FORCE)
    with pytest.raises(TypeError, match="multiple values for argument 'u0'"):
        with pytest.warns(DeprecationWarning):
            bounding_solutions(LIN, PAPER_FORCE, T, 4.0, initial_speed=4.0)


def test_deprecated_as_forcing_warns_and_is_as_thrust():
    with pytest.warns(DeprecationWarning, match="as_forcing is deprecated .* use fuzzyship."
                                                "bounds.as_thrust"):
        p = bounds.as_forcing(PAPER_FORCE)
    assert p == as_thrust(PAPER_FORCE)


def test_deprecated_exit_attributes_warn_and_match_exits():
    res = quiet(bounding_solutions, LIN, PAPER_FORCE, T, 4.0)
    with pytest.warns(DeprecationWarning, match=r"BoundsResult.upper_exits is deprecated.*"
                                                r"use BoundsResult.exits"):
        upper = res.upper_exits
    with pytest.warns(DeprecationWarning, match=r"BoundsResult.lower_exits is deprecated"):
        lower = res.lower_exits
    assert upper == exit_times(res, "upper") and len(upper) == 1
    assert upper[0] == pytest.approx(3.7651, abs=1e-4)  # Y leaves [1, 4] (Table 2.1)
    assert lower == exit_times(res, "lower") == ()


def test_the_package_itself_raises_no_deprecation_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DomainWarning)
        warnings.simplefilter("error", DeprecationWarning)
        res = subinterval_bounds(SQUARE, [1.2, 2, 4], PAPER_FORCE, T, 4.0, extrapolate=True)
        bounding_solutions(LIN, lambda s: s * s + 1, T, 4.0)
        res.exits, res.left_range, res.valid  # noqa: B018
        linear_solution(PAPER_FORCE, 5.0, -4.0, 0.0, 4.0, t_end=4.0, method="numerical")
        integration_constant(PAPER_FORCE, 5.0, -4.0, 0.0, 4.0)


# -- arrays are not read as coefficients -----------------------------------------------


REFUSAL = (r"got {kind} of 3 values, which fuzzyship.bounds does not guess at\. Polynomial "
           r"coefficients must be given as numpy\.polynomial\.Polynomial\(\[1, 0, 1\]\) "
           r"\(increasing powers: Polynomial\(\[1, 0, 1\]\) is 1 \+ t\*\*2\); sampled thrust "
           r"programmes belong to fuzzyship\.simulate\.simulate, which reads an array as "
           r"samples over t")


@pytest.mark.parametrize(
    ("value", "kind"),
    [([1, 0, 1], "a list"), ((1.0, 0.0, 1.0), "a tuple"), (np.array([1.0, 0.0, 1.0]), "an array")],
    ids=["list", "tuple", "ndarray"],
)
@pytest.mark.parametrize(
    "call",
    [
        lambda f: as_thrust(f),
        lambda f: bounding_solutions(LIN, f, T, 4.0),
        lambda f: subinterval_bounds(SQUARE, [1.2, 2, 4], f, T, 4.0),
        lambda f: track_bounds([LIN], f, T, 4.0),
        lambda f: linear_solution(f, 5.0, -4.0, 0.0, 4.0),
        lambda f: particular_solution(f, 5.0, -4.0),
        lambda f: integration_constant(f, 5.0, -4.0, 0.0, 4.0),
    ],
    ids=["as_thrust", "bounding_solutions", "subinterval_bounds", "track_bounds",
         "linear_solution", "particular_solution", "integration_constant"],
)
def test_a_bare_sequence_is_refused_not_read_as_coefficients(call, value, kind):
    with pytest.raises(ParameterError, match=REFUSAL.format(kind=kind)):
        call(value)


def test_the_refusal_names_the_fix_for_samples_too():
    samples = np.linspace(1.0, 2.0, 41)  # thrust samples over T, as simulate takes them
    with pytest.raises(ParameterError) as info:
        bounding_solutions(LIN, samples, T, 4.0)
    message = str(info.value)
    assert "got an array of 41 values" in message
    assert "numpy.polynomial.Polynomial([...])" in message  # too long to repeat
    assert "lambda t: np.interp(t, times, samples)" in message
    # ... and the callable it suggests works
    res = bounding_solutions(LIN, lambda s: np.interp(s, T, samples), T, 2.0)
    assert np.all(np.isfinite(res.lower))


def test_the_deprecated_keyword_refuses_a_bare_sequence_too():
    # the old spelling of the paper's force, forcing=[1, 0, 1], fails loudly, never silently
    with pytest.warns(DeprecationWarning, match="use thrust="):
        with pytest.raises(ParameterError, match=r"Polynomial\(\[1, 0, 1\]\)"):
            bounding_solutions(LIN, forcing=[1, 0, 1], t=T, u0=4.0)
    with pytest.warns(DeprecationWarning, match="as_thrust"):
        with pytest.raises(ParameterError, match="does not guess at"):
            bounds.as_forcing([1, 0, 1])
    # Polynomial, as the message says, gives the closed form of eqs. (2.7)-(2.8)
    res = bounding_solutions(LIN, Polynomial([1, 0, 1]), [0.5], 4.0)
    assert res.lower_constants[0] == pytest.approx(2.984, abs=1e-12)


def test_the_callable_thrust_example_of_docs_paper_runs_and_encloses():
    # docs/paper.md, "Another thrust: a callable": its code, run as written
    text = (Path(__file__).parent.parent / "docs" / "paper.md").read_text(encoding="utf-8")
    code = text.split("### Another thrust: a callable", 1)[1].split("```python\n", 1)[1]
    code = code.split("```", 1)[0]
    scope: dict = {}
    exec(compile(code, "docs/paper.md", "exec"), scope)
    res, pulse, t = scope["res"], scope["pulse"], scope["t"]
    assert "time_breakpoints and max_step = 0.1 s declared" in res.rigour
    exact = solve_ivp(lambda s, y: [pulse(s) - y[0] ** 2], (0.0, 4.0), [2.5], method="DOP853",
                      rtol=1e-12, atol=1e-14, t_eval=t, max_step=0.01).y[0]
    ok = res.valid
    assert ok.all()
    assert np.all(res.lower[ok] <= exact[ok] + 1e-9) and np.all(exact[ok] <= res.upper[ok] + 1e-9)


# -- the closed form without cancellation (docs/closed_form.md) -------------------------


@pytest.mark.parametrize("rate_times_horizon", [1e-9, 1e-6, 1e-3, 0.3, 1.0, 3.0, 30.0, 1e3])
@pytest.mark.parametrize("degree", [0, 1, 2, 4])
def test_closed_form_speed_against_a_tight_reference_for_every_time_constant(
        rate_times_horizon, degree):
    # d exp(-a t/m) + Q(t) cancels where m/a is long against t; the phi-function form
    # does not: it matches the linear ODE's solution to rounding of the speed's own
    # size, before and after the start
    rng = np.random.default_rng(degree + int(1e3 * rate_times_horizon) % 97)
    horizon, a = 10.0, 2.0
    m = a * horizon / rate_times_horizon
    thrust = Polynomial(rng.uniform(0.5, 2.0, degree + 1) * 10.0 ** -np.arange(degree + 1))
    c, t_s, y_s = 0.3, 1.5, 0.4
    sol = LinearSolution.closed_form(thrust, a, c, m, t_s, y_s)
    assert sol.is_closed_form
    # after and before the start (before it, the speed grows like exp(a |tau| / m))
    spans = [(t_s, t_s + horizon)] + [(t_s, t_s - horizon)] * (rate_times_horizon <= 30)
    for span in spans:
        t = np.linspace(*span, 41)
        ref = solve_ivp(lambda s, y: [(thrust(s) - a * y[0] - c) / m], span, [y_s],
                        method="DOP853", rtol=1e-13, atol=1e-15, t_eval=t).y[0]
        scale = np.max(np.abs(ref - y_s)) + 1e-300
        # the change of speed, not the speed, sets the size of the error
        assert np.max(np.abs(sol(t) - ref)) <= 1e-9 * scale + 1e-15, (
            np.max(np.abs(sol(t) - ref)), scale)


def test_closed_form_bounds_of_a_ship_with_a_long_time_constant_enclose_its_speed():
    # the hostile review's case: the container ship from rest under 1e4 + 100 t^3 N,
    # a time constant of hours: the lower bound was 1.8e-7 m/s above the exact speed
    # at t = 0.1 s (4 % of it) in a result called rigorous
    curve, mass = PowerLaw(6632.8, 2.0), 2.24e7
    thrust = Polynomial([1e4, 0.0, 0.0, 100.0])
    t = np.array([0.0, 0.01, 0.1, 1.0, 3.0, 10.0])
    exact = solve_ivp(lambda s, y: [(thrust(s) - curve(y[0])) / mass], (0.0, 10.0), [0.0],
                      method="DOP853", rtol=1e-13, atol=1e-16, t_eval=t).y[0]
    for res in (quiet(bounding_solutions, linearize(curve, 0.0, 2.0), thrust, t, 0.0,
                      mass=mass),
                quiet(subinterval_bounds, curve, [0.0, 1.0, 2.0], thrust, t, 0.0, mass=mass)):
        assert res.rigorous and res.valid.all()
        assert np.all(res.lower <= exact) and np.all(exact <= res.upper)
        assert np.all(res.lower[1:] < exact[1:])  # and not by being equal: a real band
    # a heavier ship and a gentler thrust: even the start was off by 5e-8 m/s
    heavy = quiet(subinterval_bounds, PowerLaw(1.0, 2.0), [1.2, 2.0, 4.0],
                  Polynomial([3.0, 0.0, 0.0, 1e-13]), np.array([0.0, 10.0, 1e3]), 1.2,
                  mass=1e8)
    assert heavy.lower[0] == 1.2 == heavy.upper[0]


def test_phi_functions_to_a_few_roundings_against_exact_rational_series():
    # docs/closed_form.md: phi_n(z) = sum_j z^j / (j + n)!, against the series summed in
    # exact rational arithmetic. Before the start (z > 0) the upward recurrence lost up
    # to 294 roundings at n = 25, z = 13 (a maintainer's review, against mpmath); the
    # downward one sums positive terms
    from fractions import Fraction
    from math import factorial

    from fuzzyship.bounds import _phi

    zs = [Fraction(-13), Fraction(-11, 2), Fraction(-3, 10), Fraction(0), Fraction(3, 10),
          Fraction(11, 2), Fraction(13), Fraction(40)]
    top = 25
    got = _phi(np.array([float(z) for z in zs]), top)
    eps = np.finfo(float).eps
    for i, z in enumerate(zs):
        for n in range(top + 1):
            exact, term, j = Fraction(0), Fraction(1, factorial(n)), 0
            while j < 40 or abs(term) > Fraction(1, 10 ** 40) * abs(exact):
                exact += term
                term = term * z / (j + n + 1)
                j += 1
            error = abs(float((Fraction(got[n, i]) - exact) / exact)) / eps
            # z <= 0: the upward recurrence amplifies by up to about n/|z| a step, which
            # for thrust degrees far beyond any used (n > 12) reaches tens of roundings
            allowed = 8 if z > 0 or n <= 12 else 128
            assert error <= allowed, (float(z), n, error)


def test_a_thrust_polynomial_that_cancels_at_its_times_is_not_called_rigorous():
    # a hostile review: 6.25 + 1e-3 (t - t0)^5 in powers of t, at t0 = 12345.6789 s, has
    # terms of 3e17 N that cancel to 6 N; floating point evaluates it to 200 N or so,
    # and the exact speed ran 0.275 m/s above an upper bound called rigorous. With time
    # measured from the start the same thrust evaluates to rounding: rigorous, enclosed
    t0 = 12345.6789
    t = np.linspace(0.0, 1.0, 11)
    in_t = 6.25 + 1e-3 * Polynomial([-t0, 1.0]) ** 5
    res = quiet(subinterval_bounds, SQUARE, [1.0, 4.0], in_t, t0 + t, 2.5, t0=t0, mass=1e3)
    assert not res.rigorous
    assert "thrust polynomial" in res.rigour and "time from the start" in res.rigour
    since_start = Polynomial([6.25, 0.0, 0.0, 0.0, 0.0, 1e-3])
    good = quiet(subinterval_bounds, SQUARE, [1.0, 4.0], since_start, t, 2.5, mass=1e3)
    assert good.rigorous
    exact = solve_ivp(lambda s, y: [(since_start(s) - y[0] * abs(y[0])) / 1e3],
                      (0.0, 1.0), [2.5], method="DOP853", rtol=1e-12, atol=1e-14,
                      t_eval=t).y[0]
    assert np.all(good.lower <= exact + 1e-12) and np.all(exact <= good.upper + 1e-12)
    assert np.all(good.lower[1:] < exact[1:])  # a real band, not equality
