"""Bools, text and masked entries are not numbers, at every public entry point.

numpy reads ``True`` as 1.0, ``"1e6"`` as 1e6 (with ``dtype=float``) and hands over the
values under a mask; each would run silently on wrong inputs. Real scalars of other
types (``Fraction``, ``Decimal``, numpy's) are numbers and are taken.
"""

from __future__ import annotations

import decimal
import math
import warnings
from fractions import Fraction

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import fuzzyship as fs
from fuzzyship.errors import ParameterError, check_positive
from fuzzyship.montecarlo import monte_carlo

T = np.linspace(0.0, 20.0, 5)
MASKED = np.ma.array([1e5, 2e5], mask=[0, 1])


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda m: fs.simulate(m, 1e5, T, [True, 5.0]), "u0 must be real numbers, got a bool"),
        (lambda m: fs.simulate(m, [True] + [1e5] * 4, T, 5.0), "thrust must be real numbers"),
        (lambda m: fs.simulate(m, 1e5, [False, True, 2.0], 5.0), "t must be real numbers"),
        (lambda m: m.step([True, 5.0], 1e5, 1.0), "u must be real numbers, got a bool"),
        (lambda m: fs.simulate(m, lambda t, u: True, T, 5.0),
         r"thrust callable returned True at t = 0\.0 s, not a number"),
        (lambda m: fs.simulate(m, lambda t, u: "1e6", T, 5.0), "returned '1e6'"),
        (lambda m: fs.simulate(m, lambda t, u: np.ma.masked, T, 5.0),
         "its value has 1 masked .missing. entries"),
        (lambda m: m.derivative(0.0, 5.0, True), "thrust must be a real number, got the bool"),
        (lambda m: m.derivative(0.0, [5.0, 6.0], "1e6"), "thrust must be a real number"),
        (lambda m: m.derivative(0.0, [5.0, 6.0], [1e6] * 3),
         r"thrust of shape \(3,\) does not match u of shape \(2,\)"),
        (lambda m: fs.Uncertainty(mass=(True, 3e7)), "uncertainty mass .low. must be a real"),
        (lambda m: fs.Uncertainty(disturbance_force=np.ma.array([-1e5, 1e5], mask=[1, 0])),
         "disturbance_force .low. has 1 masked"),
        (lambda m: monte_carlo(m, T, u0=np.full(5, 5.0), thrust=np.array([True] * 5)),
         "thrust must be a real number"),
        (lambda m: monte_carlo(m, T, u0=np.full(5, 5.0), thrust=["1e6"] * 5),
         "thrust must be"),
        (lambda m: monte_carlo(m, T, u0=np.ma.array(np.full(2, 5.0), mask=[0, 1]),
                               thrust=1e5), "u0 has 1 masked"),
        (lambda m: monte_carlo(m, T, u0=np.full(2, 5.0), thrust=MASKED), "thrust has 1 masked"),
        (lambda m: monte_carlo(m, T, u0=np.full(3, 5.0), thrust=1e5,
                               params={"mass": [True, 2e7, 2e7]}), "real numbers, got a bool"),
        (lambda m: monte_carlo(m, T, u0=np.full(3, 5.0), thrust=1e5,
                               params={"mass": [[True, 2e7, 2e7], [3e7, 3e7, 3e7]]}),
         "real numbers, got a bool"),
        (lambda m: fs.simulate(m, 1e5, T, [np.array([True, False]), np.array([5.0, 6.0])]),
         "u0 must be real numbers, got a bool"),
        (lambda m: fs.simulate(m, 1e5, T, np.array([True, 5.0], dtype=object)),
         "u0 must be a real number or array of numbers"),
        (lambda m: fs.PowerLaw(1.0, 2.0)("3"), "u must be a real number or array"),
        (lambda m: fs.fit_trial(T, [5.0] * 4 + [True], thrust=1e5, mass=1e6),
         "u must be real numbers, got a bool"),
        (lambda m: fs.fit_trial(T, np.ma.array([5.0] * 5, mask=[0, 0, 1, 0, 0]), thrust=1e5,
                                mass=1e6), "u has 1 masked"),
        (lambda m: m.curve(True), "u must be a real number, got the bool"),
        (lambda m: fs.Programme([0.0, 10.0], [1e5, 2e5])(True), "t must be a real number"),
        (lambda m: fs.bounds.linear_solution(math.cos, 1.0, 0.0, 0.0, 1.0, t_end=2.0)("1"),
         "t must be a real number or array"),
        (lambda m: fs.blend.BlendTable.line("2", 1.0, (0.0, 1.0)), "slope must be a real number"),
        (lambda m: fs.blend.BlendTable.line(2.0, 1.0, (1.0, 0.0)), "lo < hi"),
        (lambda m: fs.linearize(fs.PowerLaw(1.0, 2.0), 1.0, 4.0).secant("2"),
         "u must be a real number or array"),
        (lambda m: m.firing_strengths(True), "u must be a real number, got the bool"),
        (lambda m: m.step(5.0, 1e5, 1.0, disturbance=10**400),
         "disturbance and current must be finite"),
        (lambda m: m.jacobian(np.array([5.0, 10.0])),
         r"u0 must be one operating speed \[m/s\], got an array of shape \(2,\)"),
        (lambda m: fs.blend.evaluate(m.table, [True, 5.0]), "u must be real numbers"),
        (lambda m: m.regimes[0].membership(np.ma.array([1.0, 2.0], mask=[0, 1])),
         "speed u has 1 masked"),
        (lambda m: fs.controllers.SpeedFeedback(m, 10.0, 2e6, thrust_limits=("0", True)),
         "thrust_limits must be None, a pair"),
    ],
)
def test_non_numbers_are_refused_naming_the_argument(ship, call, match):
    with pytest.raises(ParameterError, match=match):
        call(ship)


def test_other_real_scalars_are_numbers(ship):
    assert check_positive("dt", Fraction(1, 2)) == 0.5
    assert check_positive("dt", decimal.Decimal("0.5")) == 0.5
    assert check_positive("dt", np.array(0.5)) == 0.5
    for bad in (True, np.bool_(True), "0.5", None):
        with pytest.raises(ParameterError, match="dt must be a real number"):
            check_positive("dt", bad)
    plain = fs.simulate(ship, lambda t, u: 1e5, T, 5.0).nominal
    for value in (decimal.Decimal("1e5"), np.float32(1e5), np.array([1e5])):
        np.testing.assert_array_equal(fs.simulate(ship, lambda t, u, v=value: v, T,
                                                  5.0).nominal, plain)
    # a masked array with nothing masked is its values
    np.testing.assert_array_equal(
        fs.simulate(ship, np.ma.array(np.full(5, 1e5)), T, 5.0).nominal, plain)


@pytest.mark.parametrize("times", [5, 7], ids=["n == len(t)", "n != len(t)"])
def test_monte_carlo_takes_one_thrust_per_scenario_flat_or_as_a_column(ship, times):
    # five scenarios: with five output times too, simulate would refuse a flat (n,)
    # thrust as ambiguous; monte_carlo's (n,) is documented as one per scenario
    t = np.linspace(0.0, 20.0, times)
    u0 = np.array([5.0, 6.0, 7.0, 8.0, 9.0])
    thrust = np.array([1e5, 2e5, 3e5, 4e5, 5e5])
    alone = [fs.simulate(ship, float(f), t, float(u), outputs="final").final.nominal
             for f, u in zip(thrust, u0, strict=True)]
    for given in (thrust, thrust[:, None]):
        res = monte_carlo(ship, t, u0=u0, thrust=given, outputs="final")
        np.testing.assert_allclose(res.final.nominal, alone, rtol=1e-12)


def test_numerical_bounds_say_they_are_not_a_proof_and_the_closed_form_is():
    lin = fs.linearize(fs.PowerLaw(1.0, 2.0), 1.0, 4.0)
    t = np.linspace(0.0, 2.0, 21)
    closed = fs.bounding_solutions(lin, np.polynomial.Polynomial([6.0]), t, 2.0)
    assert closed.rigorous and closed.rigour == ""
    bare = fs.bounding_solutions(lin, lambda s: 6.0, t, 2.0)
    assert not bare.rigorous and "declare its jump times in time_breakpoints" in bare.rigour
    declared = fs.bounding_solutions(lin, lambda s: 6.0, t, 2.0, time_breakpoints=[1.0],
                                     max_step=0.1)
    assert "time_breakpoints and max_step = 0.1 s declared" in declared.rigour
    # breakpoints outside the span declare nothing
    outside = fs.bounding_solutions(lin, lambda s: 6.0, t, 2.0, time_breakpoints=[5.0],
                                    max_step=0.1)
    assert "declare its jump times" in outside.rigour


def test_a_tiny_time_constant_is_not_refused_by_the_default_max_step():
    # m/a = 2e-5 s over 4 s: capping every step at m/a would need 2e5 steps; the default
    # gives way to the error control and stability instead, and the bounds still hold
    lin = fs.linearize(fs.PowerLaw(1.0, 2.0), 1.0, 4.0)
    t = np.linspace(0.0, 4.0, 9)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # and no warning on the way
        res = fs.bounding_solutions(lin, lambda s: 4.0 + math.sin(s), t, 2.0, mass=1e-4)
    exact = solve_ivp(lambda s, y: [(4.0 + math.sin(s) - y[0] ** 2) / 1e-4], (0.0, 4.0), [2.0],
                      method="Radau", rtol=1e-12, atol=1e-14, t_eval=t).y[0]
    assert np.all(res.lower <= exact + 1e-8) and np.all(exact <= res.upper + 1e-8)


def test_a_scheduled_pi_is_refused_by_simulate_naming_where_its_loop_closes(ship):
    from fuzzyship.controllers import ScheduledPI

    pi = ScheduledPI.from_poles(ship, 0.02, 1.0)
    with pytest.raises(ParameterError, match=r"a ScheduledPI has an integrator state.*"
                                             r"controller_nlsys") as info:
        fs.simulate(ship, pi, T, 5.0)
    assert len(str(info.value)) < 500  # not the controller's whole repr


def test_a_long_object_is_named_briefly_in_the_message():
    from fuzzyship.errors import check_finite

    with pytest.raises(ParameterError) as info:
        check_finite("thrust", {"gains": list(range(1000))})
    message = str(info.value)
    assert "(a dict)" in message and len(message) < 200
