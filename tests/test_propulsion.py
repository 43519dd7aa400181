"""Tests of fuzzyship.propulsion: propeller thrust from shaft speed."""

from __future__ import annotations

import dataclasses
import pickle
from pathlib import Path

import numpy as np
import pytest
from scipy import optimize

import fuzzyship as fs
from fuzzyship import PowerLaw
from fuzzyship.errors import DomainError, ParameterError
from fuzzyship.propulsion import (
    Propeller,
    PropellerThrust,
    container_ship_propeller,
    rev_per_s_to_rpm,
    rpm_to_rev_per_s,
)

# Son & Nomoto (1981) container ship as in Fossen's MSS container.m: hull resistance
# R = -(rho/2) L^2 X'_uu u^2 with L = 175 m, X'_uu = -0.0004226.
CONTAINER_RESISTANCE = PowerLaw(6632.8, 2.0)  # [N]

CONTAINER_RPM = (70.0, 120.0, 160.0)


def container_steady_speed(rpm):
    """Steady speed [m/s] of MSS container.m's propeller against R = 6632.8 u|u|.

    No published steady speed is known, so it is solved here from the model's inputs
    (D = 6.533 m, K_T = 0.527 - 0.455 J, w = 0.184, t = 0.175, rho = 1025): with
    J = u (1 - w)/(n D), (1 - t) rho D^4 K_T n^2 = C u^2 is C u^2 - b u - a = 0.
    """
    D, w, t, rho, k0, k1, C = 6.533, 0.184, 0.175, 1025.0, 0.527, -0.455, 6632.8
    n = rpm / 60.0
    a = (1 - t) * rho * D**4 * k0 * n**2
    b = (1 - t) * rho * D**3 * k1 * (1 - w) * n  # < 0
    return 2 * a / (np.sqrt(b**2 + 4 * C * a) - b)  # the positive root, no cancellation


@pytest.fixture
def ship():
    return container_ship_propeller()


def direct_thrust(prop, u, n):
    """The textbook form rho D^4 K_T(J) n|n|, valid for n != 0 only."""
    J = (1 - prop.wake_fraction) * np.asarray(u) / (np.asarray(n) * prop.diameter)
    kt = np.polynomial.polynomial.polyval(J, prop.kt)
    return prop.water_density * prop.diameter**4 * kt * n * np.abs(n)


# -- (a) container ship steady speeds ----------------------------------------------


@pytest.mark.parametrize("rpm", CONTAINER_RPM)
def test_container_ship_steady_speed(ship, rpm):
    n = rpm_to_rev_per_s(rpm)

    def surplus(u):
        return float(ship.net_thrust(u, n) - CONTAINER_RESISTANCE(u))

    u_steady = optimize.brentq(surplus, 0.0, 40.0, xtol=1e-13)
    np.testing.assert_allclose(
        u_steady, container_steady_speed(rpm), rtol=1e-12, err_msg=f"steady speed at {rpm} rpm"
    )


def test_container_ship_parameters(ship):
    assert ship.diameter == 6.533
    assert ship.kt == (0.527, -0.455)
    assert ship.wake_fraction == 0.184
    assert ship.thrust_deduction == 0.175
    assert ship.water_density == 1025.0
    assert rev_per_s_to_rpm(ship.max_shaft_speed) == pytest.approx(160.0, rel=1e-15)


def test_matches_textbook_form_away_from_zero(ship):
    u = np.linspace(-10.0, 20.0, 31)[:, None]
    n = np.array([-2.5, -1.0, -0.1, 0.05, 0.7, 2.0, 8 / 3])[None, :]
    np.testing.assert_allclose(ship.thrust(u, n), direct_thrust(ship, u, n), rtol=1e-12)
    np.testing.assert_allclose(
        ship.net_thrust(u, n), (1 - ship.thrust_deduction) * ship.thrust(u, n), rtol=1e-15
    )
    cubic = Propeller(4.0, (0.45, -0.3, -0.1, 0.02), wake_fraction=0.25)
    np.testing.assert_allclose(cubic.thrust(u, n), direct_thrust(cubic, u, n), rtol=1e-11)


def test_advance_ratio_and_kt(ship):
    J = ship.advance_ratio(10.0, 2.0)
    assert J == pytest.approx((1 - 0.184) * 10.0 / (2.0 * 6.533), rel=1e-15)
    assert ship.kt_at(J) == pytest.approx(0.527 - 0.455 * J, rel=1e-15)
    assert np.isposinf(ship.advance_ratio(1.0, 0.0))
    assert np.isnan(ship.advance_ratio(0.0, 0.0))


def test_broadcasting_and_shapes(ship):
    u = np.linspace(0, 15, 4)
    n = np.array([[0.5], [1.0], [2.0]])
    assert ship.thrust(u, n).shape == (3, 4)
    assert ship.dthrust_du(u, n).shape == (3, 4)
    assert ship.dthrust_dn(u, n).shape == (3, 4)
    assert np.ndim(ship.thrust(5.0, 1.0)) == 0


def test_astern_symmetry(ship):
    # T(-u, -n) = -T(u, n): J is unchanged and n|n| changes sign
    u = np.linspace(-12, 12, 25)[:, None]
    n = np.linspace(-2.5, 2.5, 21)[None, :]
    np.testing.assert_allclose(ship.thrust(-u, -n), -ship.thrust(u, n), rtol=1e-14, atol=1e-6)


def test_crash_stop_brakes_harder_than_bollard(ship):
    # u > 0, n < 0: J < 0 and K_T = k0 + |k1||J| > k0
    n = -1.5
    bollard = ship.thrust(0.0, n)
    assert bollard < 0
    assert ship.thrust(8.0, n) < bollard


def test_rpm_helpers():
    assert rpm_to_rev_per_s(120.0) == 2.0
    assert rev_per_s_to_rpm(2.0) == 120.0
    assert isinstance(rpm_to_rev_per_s(60), float)
    rpm = np.array([-90.0, 0.0, 30.0])
    np.testing.assert_array_equal(rev_per_s_to_rpm(rpm_to_rev_per_s(rpm)), rpm)


# -- (b) analytic derivatives against finite differences ---------------------------


@pytest.mark.parametrize(
    "prop",
    [
        container_ship_propeller(),
        Propeller(4.0, (0.45, -0.3, -0.1, 0.02), wake_fraction=0.25, thrust_deduction=0.1),
        Propeller(2.0, (0.3,)),
    ],
    ids=["container", "cubic", "constant"],
)
def test_derivatives_match_finite_differences(prop):
    u = np.linspace(-9.0, 18.0, 19)[:, None]
    n = np.array([-2.4, -1.1, -0.3, 0.2, 0.9, 1.7, 2.6])[None, :]
    hu, hn = 1e-5, 1e-7
    fd_u = (prop.net_thrust(u + hu, n) - prop.net_thrust(u - hu, n)) / (2 * hu)
    fd_n = (prop.net_thrust(u, n + hn) - prop.net_thrust(u, n - hn)) / (2 * hn)
    scale_u = np.max(np.abs(fd_u)) + 1.0
    scale_n = np.max(np.abs(fd_n)) + 1.0
    np.testing.assert_allclose(prop.dthrust_du(u, n), fd_u, rtol=1e-6, atol=1e-7 * scale_u)
    np.testing.assert_allclose(prop.dthrust_dn(u, n), fd_n, rtol=1e-6, atol=1e-7 * scale_n)


def test_linear_derivatives_closed_form(ship):
    u, n = 9.0, 1.8
    rho, D, w, t = 1025.0, 6.533, 0.184, 0.175
    assert ship.dthrust_du(u, n) == pytest.approx((1 - t) * rho * D**3 * -0.455 * (1 - w) * n)
    assert ship.dthrust_dn(u, n) == pytest.approx(
        (1 - t) * rho * D**4 * (2 * 0.527 * n - 0.455 * (1 - w) * u / D)
    )


def test_derivatives_at_zero_shaft_speed(ship):
    u = np.array([-5.0, 0.0, 5.0])
    # T(u, 0) = 0 for all u, so dT/du = 0 there; dT/dn is the mean of the one-sided
    # slopes of the |n| kink
    np.testing.assert_array_equal(ship.dthrust_du(u, 0.0), 0.0)
    np.testing.assert_array_equal(ship.dthrust_dn(u, 0.0), 0.0)
    h = 1e-9
    right = ship.net_thrust(u, h) / h
    left = -ship.net_thrust(u, -h) / h
    np.testing.assert_allclose(ship.dthrust_dn(u, 0.0), (left + right) / 2, atol=1e-3)


# -- (c) finite at n = 0 and continuity --------------------------------------------


def test_finite_and_zero_at_zero_shaft_speed(ship):
    u = np.linspace(-20, 20, 41)
    with np.errstate(all="raise"):
        T = ship.thrust(u, 0.0)
        dT = ship.dthrust_du(u, 0.0), ship.dthrust_dn(u, 0.0)
    assert np.all(np.isfinite(T)) and np.all(np.isfinite(dT))
    np.testing.assert_array_equal(T, 0.0)
    cubic = Propeller(4.0, (0.45, -0.3, -0.1, 0.02))
    with np.errstate(all="raise"):
        np.testing.assert_array_equal(cubic.thrust(u, 0.0), 0.0)
        assert np.all(np.isfinite(cubic.dthrust_dn(u, 0.0)))


def test_linear_kt_continuous_through_zero(ship):
    # |T(u, n)| <= rho D^4 (k0 n^2 + |k1| (1-w) |u| |n| / D): it vanishes linearly in n
    u = np.linspace(-20, 20, 41)[:, None]
    n = np.array([-1e-3, -1e-6, -1e-9, 1e-9, 1e-6, 1e-3])[None, :]
    bound = 1025.0 * 6.533**4 * (0.527 * n**2 + 0.455 * (1 - 0.184) * np.abs(u) * np.abs(n) / 6.533)
    T = ship.thrust(u, n)
    assert np.all(np.abs(T) <= bound * (1 + 1e-12))
    # continuity at n = 0 along a fine sweep: no jumps bigger than the local slope allows
    n_sweep = np.linspace(-0.01, 0.01, 2001)
    T_sweep = ship.thrust(15.0, n_sweep)
    slope = np.max(np.abs(ship.dthrust_dn(15.0, n_sweep))) / (1 - 0.175)
    assert np.max(np.abs(np.diff(T_sweep))) <= slope * (n_sweep[1] - n_sweep[0]) * (1 + 1e-9)


def test_quadratic_kt_jumps_at_zero_as_documented():
    # k2 J^2 n|n| = k2 a^2 sgn(n): bounded, with a jump of 2 k2 a^2 rho D^4 across n = 0
    prop = Propeller(3.0, (0.4, -0.2, -0.05), wake_fraction=0.1)
    a = 0.9 * 6.0 / 3.0
    eps = 1e-12
    jump = prop.thrust(6.0, eps) - prop.thrust(6.0, -eps)
    assert jump == pytest.approx(2 * -0.05 * a**2 * 1025.0 * 3.0**4, rel=1e-9)
    assert prop.thrust(6.0, 0.0) == 0.0


# -- (d) inverse: shaft_speed_for ---------------------------------------------------


def test_shaft_speed_for_round_trip_thrust(ship):
    ship = dataclasses.replace(ship, max_shaft_speed=None)  # thrusts beyond 160 rpm too
    u = np.linspace(-15, 18, 23)[:, None]
    T = np.linspace(-2.0e6, 3.0e6, 26)[None, :]
    n = ship.shaft_speed_for(u, T)
    assert n.shape == (23, 26)
    np.testing.assert_allclose(
        ship.net_thrust(u, n), np.broadcast_to(T, n.shape), rtol=1e-10, atol=1e-6
    )
    # the shaft turns the way it pushes
    np.testing.assert_array_equal(np.sign(n), np.sign(np.broadcast_to(T, n.shape)))


def test_shaft_speed_for_round_trip_speed(ship):
    # n -> T -> n is the identity whenever T and n have the same sign (the branch
    # the inverse returns; for a linear K_T with k0 > 0 it is unique)
    u = np.linspace(-15, 18, 23)[:, None]
    n = np.linspace(-8 / 3, 8 / 3, 41)[None, :]
    T = ship.net_thrust(u, n)
    same_sign = np.sign(T) == np.sign(n)
    assert same_sign.sum() > 0.8 * same_sign.size
    back = ship.shaft_speed_for(u, T)
    np.testing.assert_allclose(
        back[same_sign], np.broadcast_to(n, T.shape)[same_sign], rtol=1e-10, atol=1e-12
    )


def test_shaft_speed_for_steady_speed(ship):
    # the shaft speed that holds the container ship at u is the inverse of (a)
    for rpm in CONTAINER_RPM:
        u = container_steady_speed(rpm)
        n = ship.shaft_speed_for(u, CONTAINER_RESISTANCE(u))
        assert rev_per_s_to_rpm(float(n)) == pytest.approx(rpm, rel=1e-12)


def test_shaft_speed_for_zero_thrust(ship):
    np.testing.assert_array_equal(ship.shaft_speed_for([-3.0, 0.0, 3.0], 0.0), 0.0)


@pytest.mark.parametrize(
    "kt", [(0.45, -0.3, -0.1, 0.02), (0.5, -0.4, -0.05)], ids=["cubic", "quadratic"]
)
def test_shaft_speed_for_general_polynomial(kt):
    prop = Propeller(4.0, kt, wake_fraction=0.2, thrust_deduction=0.15)
    u = np.array([-6.0, 0.0, 2.0, 7.5])[:, None]
    T = np.array([-4e5, -1e4, 5e3, 2e5, 9e5])[None, :]
    n = prop.shaft_speed_for(u, T)
    np.testing.assert_allclose(prop.net_thrust(u, n), np.broadcast_to(T, n.shape), rtol=1e-9)
    np.testing.assert_array_equal(np.sign(n), np.sign(np.broadcast_to(T, n.shape)))


def test_general_solver_agrees_with_closed_form(ship):
    # a zero quadratic coefficient keeps the closed form; the general solver must agree
    for u, T in [(0.0, 1e6), (10.0, 2e6), (10.0, -5e5), (-8.0, 3e5), (-8.0, -1e6)]:
        tau = abs(T) / ((1 - 0.175) * 1025.0 * 6.533**4)
        a = (1 - 0.184) * u / 6.533
        n_general = ship._solve_general(float(np.sign(T)), a, tau, u, T)
        assert n_general == pytest.approx(float(ship.shaft_speed_for(u, T)), rel=1e-12)


def test_shaft_speed_for_no_solution():
    # k2 > 0: T -> rho D^4 k2 a^2 sgn(n) as n -> 0 (the documented jump), so thrusts
    # smaller than that are made by no shaft speed at all
    prop = Propeller(4.0, (0.5, -0.4, 0.05), wake_fraction=0.2, thrust_deduction=0.15)
    floor = float(prop.net_thrust(-6.0, 1e-9))
    assert floor > 5000.0
    assert float(prop.net_thrust(-6.0, -1e-9)) == pytest.approx(-floor)
    with pytest.raises(DomainError, match=r"no shaft speed of sign \+1 gives net thrust 5000\.0 N"):
        prop.shaft_speed_for(-6.0, 5000.0)
    assert float(prop.net_thrust(-6.0, prop.shaft_speed_for(-6.0, 2 * floor))) == pytest.approx(
        2 * floor
    )


def test_shaft_speed_for_beyond_max(ship):
    with pytest.raises(DomainError, match=r"needs shaft speed .* beyond max_shaft_speed"):
        ship.shaft_speed_for(0.0, 1e8)


# -- thrust_function ----------------------------------------------------------------


def test_thrust_function_constant(ship):
    n = rpm_to_rev_per_s(120.0)
    f = ship.thrust_function(n)
    assert isinstance(f, PropellerThrust)
    assert f(0.0, 10.0) == ship.net_thrust(10.0, n)
    assert f(123.0, 10.0) == f(0.0, 10.0)
    np.testing.assert_array_equal(f(0.0, np.array([1.0, 2.0])), ship.net_thrust([1.0, 2.0], n))
    assert pickle.loads(pickle.dumps(f)) == f


def test_thrust_function_programme_saturates(ship):
    f = ship.thrust_function(lambda t: 0.05 * t)  # ramp [rev/s]
    assert f(20.0, 5.0) == ship.net_thrust(5.0, 1.0)
    nmax = ship.max_shaft_speed
    assert f(100.0, 5.0) == ship.net_thrust(5.0, nmax)  # 5 rev/s: held, without a word
    # 50 rev/s is 18 times the limit: held too, with a question (rpm given for rev/s?)
    with pytest.warns(fs.UnitsWarning, match=r"returned 50\.0 rev/s at t = 1000\.0 s, 10 or "
                      r"more times max_shaft_speed .* if it is in rpm"):
        assert f(1000.0, 5.0) == ship.net_thrust(5.0, nmax)
    with pytest.warns(fs.UnitsWarning):
        assert f.shaft_speed_at(-1000.0) == -nmax
    unlimited = Propeller(6.533, (0.527, -0.455)).thrust_function(lambda t: 0.05 * t)
    assert unlimited.shaft_speed_at(1000.0) == 50.0


# -- (e) validation -------------------------------------------------------------------

GOOD = dict(diameter=6.533, kt=(0.527, -0.455))


@pytest.mark.parametrize(
    "changes, match",
    [
        ({"diameter": -1.0}, r"diameter must be finite and > 0, got -1\.0"),
        ({"diameter": 0.0}, r"diameter must be finite and > 0, got 0\.0"),
        ({"diameter": float("nan")}, r"diameter must be finite and > 0, got nan"),
        ({"diameter": "6"}, r"diameter must be a real number, got '6'"),
        ({"kt": ()}, r"kt must hold at least one coefficient"),
        ({"kt": []}, r"kt must hold at least one coefficient"),
        ({"kt": "0.5"}, r"kt must be a 1-D sequence"),
        ({"kt": 0.5}, r"kt must be a 1-D sequence"),
        ({"kt": [[0.5, 0.1]]}, r"kt must be a 1-D sequence"),
        ({"kt": (0.5, float("inf"))}, r"kt must be finite, .* containing inf"),
        ({"kt": (0.5, "x")}, r"kt must be a real number or array of numbers"),
        ({"kt": (0.0, -0.4)}, r"kt\[0\] = K_T\(0\), the bollard thrust .* > 0, got 0\.0"),
        ({"kt": (-0.5,)}, r"kt\[0\] .* must be > 0, got -0\.5"),
        ({"wake_fraction": -0.1}, r"wake_fraction must be finite and >= 0, got -0\.1"),
        ({"wake_fraction": 1.0}, r"wake_fraction \(w\) must be in \[0, 1\), got 1\.0"),
        ({"wake_fraction": float("inf")}, r"wake_fraction must be finite and >= 0, got inf"),
        ({"thrust_deduction": -0.2}, r"thrust_deduction must be finite and >= 0, got -0\.2"),
        ({"thrust_deduction": 1.5}, r"thrust_deduction \(t\) must be in \[0, 1\), got 1\.5"),
        ({"thrust_deduction": None}, r"thrust_deduction must be a real number, got None"),
        ({"water_density": 0.0}, r"water_density must be finite and > 0, got 0\.0"),
        ({"water_density": -1025.0}, r"water_density must be finite and > 0, got -1025\.0"),
        ({"max_shaft_speed": 0.0}, r"max_shaft_speed must be finite and > 0, got 0\.0"),
        ({"max_shaft_speed": -2.0}, r"max_shaft_speed must be finite and > 0, got -2\.0"),
        ({"max_shaft_speed": float("inf")}, r"max_shaft_speed must be finite and > 0, got inf"),
        ({"max_shaft_speed": True}, r"max_shaft_speed must be a real number, got True"),
    ],
)
def test_constructor_validation(changes, match):
    with pytest.raises(ParameterError, match=match):
        Propeller(**{**GOOD, **changes})


def test_kt_is_stored_as_float_tuple():
    prop = Propeller(2.0, np.array([0.5, -0.3]))
    assert prop.kt == (0.5, -0.3)
    assert all(type(k) is float for k in prop.kt)
    assert prop.degree == 1
    assert Propeller(2.0, [0.5, -0.3, 0.0]).degree == 1
    with pytest.raises(AttributeError):
        prop.diameter = 3.0


@pytest.mark.parametrize(
    "method", ["advance_ratio", "thrust", "net_thrust", "dthrust_du", "dthrust_dn"]
)
def test_method_input_validation(ship, method):
    f = getattr(ship, method)
    with pytest.raises(ParameterError, match=r"u must be finite, got nan"):
        f(float("nan"), 1.0)
    with pytest.raises(ParameterError, match=r"n must be finite, got array of shape \(2,\) .*inf"):
        f(1.0, [1.0, np.inf])
    with pytest.raises(ParameterError, match=r"u must be a real number or array .* got 'fast'"):
        f("fast", 1.0)
    # 70 passed as rev/s instead of rpm
    with pytest.raises(DomainError, match=r"n = 70\.0 rev/s \(4200\.0 rpm\) exceeds max_shaft"):
        f(5.0, 70.0)
    with pytest.raises(DomainError, match=r"n = -3\.0 rev/s .* exceeds max_shaft_speed"):
        f(5.0, [1.0, -3.0])


def test_shaft_speed_for_validation(ship):
    with pytest.raises(ParameterError, match=r"net_thrust must be finite, got inf"):
        ship.shaft_speed_for(5.0, np.inf)
    with pytest.raises(ParameterError, match=r"u must be finite, got nan"):
        ship.shaft_speed_for(np.nan, 1e5)


def test_rpm_helper_validation():
    with pytest.raises(ParameterError, match=r"rpm must be finite, got nan"):
        rpm_to_rev_per_s(float("nan"))
    with pytest.raises(ParameterError, match=r"n must be a real number or array of numbers"):
        rev_per_s_to_rpm("fast")


@pytest.mark.parametrize(
    "programme, match",
    [
        (70.0, r"constant shaft speed n_of_t = 70\.0 rev/s \(4200\.0 rpm\) exceeds max_shaft"),
        (-3.0, r"constant shaft speed n_of_t = -3\.0 rev/s .* exceeds max_shaft_speed"),
        (float("nan"), r"n_of_t must be finite, got nan"),
        ("fast", r"n_of_t must be a shaft speed \[rev/s\], a callable t -> n or a feedback "
                 r"law \(t, u\) -> n, got 'fast'"),
        (True, r"n_of_t must be a shaft speed .* got True"),
        (None, r"n_of_t must be a shaft speed .* got None"),
    ],
)
def test_thrust_function_validation(ship, programme, match):
    with pytest.raises(ParameterError, match=match):
        ship.thrust_function(programme)


def test_thrust_function_bad_programme_output(ship):
    with pytest.raises(ParameterError, match=r"non-finite value nan \[rev/s\] at t = 2\.0 s"):
        ship.thrust_function(lambda t: float("nan"))(2.0, 5.0)
    with pytest.raises(ParameterError, match=r"returned 'x' at t = 1\.0 s, not a number"):
        ship.thrust_function(lambda t: "x")(1.0, 5.0)
    with pytest.raises(ParameterError, match=r"propeller must be a Propeller, got 3"):
        PropellerThrust(3, 1.0)


def test_an_optimisers_round_off_at_the_shaft_speed_limit_is_the_limit():
    # a new user's review: do-mpc's IPOPT returned 160.0000016 rpm against bounds of
    # 160 rpm (it relaxes bounds by 1e-8 of their size), and simulate refused it
    from fuzzyship.propulsion import SHAFT_SPEED_SLACK

    ship = fs.load_model(Path(__file__).parents[1] / "configs" / "container_ship.yaml")
    prop = ship.propeller
    nmax = prop.max_shaft_speed
    t = [0.0, 5.0]
    over = nmax * (1.0 + 0.5 * SHAFT_SPEED_SLACK)
    at_limit = ship.simulate(t=t, u0=5.0, shaft_speed=nmax)
    rounded = ship.simulate(t=t, u0=5.0, shaft_speed=over, reference=True)
    # simulated as given, not clipped (a hostile review: clipped, the bounds missed the
    # ship driven by the command given by 1e-6 m/s)
    assert rounded.final.nominal > at_limit.final.nominal
    assert rounded.lower[-1] <= rounded.reference[-1] <= rounded.upper[-1]
    assert prop.net_thrust(5.0, over) > prop.net_thrust(5.0, nmax)
    assert prop.net_thrust(5.0, -over) < prop.net_thrust(5.0, -nmax)
    beyond = nmax * (1.0 + 10.0 * SHAFT_SPEED_SLACK)
    with pytest.raises(DomainError, match=r"exceeds max_shaft_speed .*; saturate the "
                                          r"command first$"):
        ship.simulate(t=t, u0=5.0, shaft_speed=beyond)
    with pytest.raises(DomainError, match=r"; saturate the command first$"):
        prop.net_thrust(5.0, beyond)
    # the units hint only where the value looks like rpm
    with pytest.raises(DomainError, match=r"; n is in rev/s, not rpm$"):
        ship.simulate(t=t, u0=5.0, shaft_speed=120.0)


def test_a_thrust_a_hair_beyond_the_limits_inverts_as_the_shaft_speed_is_accepted():
    # a maintainer's review: shaft_speed_for refused the thrust of an accepted shaft
    # speed a hair beyond the limit
    from fuzzyship.propulsion import SHAFT_SPEED_SLACK

    prop = fs.load_model(Path(__file__).parents[1] / "configs" / "container_ship.yaml").propeller
    n = prop.max_shaft_speed * (1.0 + 0.5 * SHAFT_SPEED_SLACK)
    assert prop.shaft_speed_for(6.0, prop.net_thrust(6.0, n)) == pytest.approx(n, rel=1e-12)
    far = prop.net_thrust(6.0, prop.max_shaft_speed) * 1.01
    with pytest.raises(DomainError, match="beyond max_shaft_speed"):
        prop.shaft_speed_for(6.0, far)
