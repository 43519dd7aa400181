"""Programme.hold: a sampled controller's zero-order hold, as the engine sees it."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

import fuzzyship as fs
from fuzzyship.errors import ParameterError


def test_hold_is_piecewise_constant_and_right_continuous():
    p = fs.Programme.hold([0.0, 20.0, 40.0], [60.0, 66.0, 72.0])
    t = np.array([0.0, 10.0, 19.999, 20.0, 39.0, 40.0, 100.0])
    assert_allclose(p(t), [60, 60, 60, 66, 66, 72, 72])
    rows = fs.Programme.hold([0.0, 5.0], [[1.0, 2.0], [3.0, 4.0]])
    assert_allclose(rows(np.array([1.0, 6.0])), [[1, 2], [3, 4]])


def test_held_thrust_simulates_like_piecewise_constant_steps(ship):
    # one run under the hold equals chaining model.step over the intervals, up to the
    # integration: their step sequences differ (simulate goes on past each corner at the
    # step size it had, step starts afresh), so both are held to the engine's error
    # allowance, the numerical margin, of a tight run (they differ by up to 1e-8 m/s and
    # lie 2e-8 to 7e-8 from it, on margins of 1.4e-7 to 2.9e-7)
    times, thrust = [0.0, 30.0, 60.0], [8e5, 2e5, 1.2e6]
    t = [0.0, 30.0, 60.0, 90.0]
    res = ship.simulate(fs.Programme.hold(times, thrust), t, 6.0)
    tight = ship.simulate(fs.Programme.hold(times, thrust), t, 6.0, rtol=1e-13)
    u = 6.0
    for k, f in enumerate(thrust):
        u = ship.step(u, f, 30.0)
        margin = res.numerical_margin[k + 1]
        assert res.nominal[k + 1] == pytest.approx(tight.nominal[k + 1], abs=margin)
        assert u == pytest.approx(tight.nominal[k + 1], abs=margin)
        assert u == pytest.approx(res.nominal[k + 1], abs=margin)


@pytest.mark.parametrize(("times", "values", "match"), [
    ([0.0, 0.0], [1.0, 2.0], "strictly increasing"),
    ([0.0, 1.0], [1.0], "shape"),
    ([0.0, np.nan], [1.0, 2.0], "finite"),
])
def test_hold_refuses_bad_input(times, values, match):
    with pytest.raises(ParameterError, match=match):
        fs.Programme.hold(times, values)


def test_one_thrust_per_scenario_is_never_silently_read_as_samples(ship):
    # with as many scenarios as output times, shape (n,) could be either: refused, with
    # both spellings; (n, 1) is one constant per scenario, (1, n) samples shared by all
    t = np.linspace(0.0, 30.0, 3)
    u0 = np.array([8.0, 9.0, 10.0])
    thrust = np.array([4e5, 5e5, 6e5])
    with pytest.raises(ParameterError, match=r"thrust of shape \(3,\) is ambiguous with 3 "
                                             r"scenarios and 3 output times.*\(3, 1\).*\(1, 3\)"):
        fs.simulate(ship, thrust, t, u0)
    constants = fs.simulate(ship, thrust[:, None], t, u0)
    for i in range(3):
        alone = fs.simulate(ship, float(thrust[i]), t, float(u0[i]))
        assert_allclose(constants.nominal[i], alone.nominal, rtol=1e-12)
    samples = fs.simulate(ship, thrust[None, :], t, u0)
    assert not np.allclose(samples.nominal, constants.nominal)
    # with another count of output times, shape (n,) stays one constant per scenario
    longer = fs.simulate(ship, thrust, np.linspace(0.0, 30.0, 4), u0)
    assert_allclose(longer.nominal[:, [0, 3]], constants.nominal[:, [0, 2]], rtol=1e-12)
