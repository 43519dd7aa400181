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
