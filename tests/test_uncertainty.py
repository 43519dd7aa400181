"""Bounds under interval parameters: every member of the family is enclosed.

A member is a ship ``m du/dt = T(t, u; w, t_d) - k R(u - c(t)) + d(t)`` with constant
``k, m, w, t_d`` in their intervals and any histories ``c(t)``, ``d(t)`` inside their
bounds. Each member's exact speed is computed independently by ``solve_ivp`` (DOP853,
rtol 1e-12, restarted at the programme's corners) and must lie between the bounds
wherever ``result.valid``, with a slack of ``SLACK * max(1, |u|)`` for the reference's
own error.
"""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

import numpy as np
import pytest

import fuzzyship as fs
from fuzzyship.controllers import SpeedFeedback
from fuzzyship.errors import ParameterError
from fuzzyship.propulsion import rpm_to_rev_per_s
from fuzzyship.uncertainty import Uncertainty
from helpers import restarted_solution

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
SLACK = 1e-10


def member(model, *, k=1.0, m=None, d=lambda t: 0.0, c=lambda t: 0.0, w=None, td=None,
           thrust=None, rpm=None, edges=(), t=None, u0=0.0):
    """The exact speed of one member at times ``t``."""
    m = model.total_mass if m is None else m
    prop = model.propeller
    if prop is not None and (w is not None or td is not None):
        prop = dataclasses.replace(prop, wake_fraction=prop.wake_fraction if w is None else w,
                                   thrust_deduction=prop.thrust_deduction if td is None else td)
    curve = model.curve

    def force(tt, u, mid):
        if rpm is not None:
            n = rpm_to_rev_per_s(rpm(mid if tt == mid else tt, mid))
            return float(prop.net_thrust(u - c(tt), n))
        return float(thrust(tt, u, mid))

    def rate(tt, u, mid):
        return (force(tt, u, mid) - k * float(curve(u - c(tt))) + d(tt)) / m

    return restarted_solution(rate, t, u0, edges, atol=1e-13, pieces=50)


def assert_encloses(res, exact, row=None):
    valid = res.valid if row is None else res.valid[row]
    lower = res.lower if row is None else res.lower[row]
    upper = res.upper if row is None else res.upper[row]
    slack = SLACK * np.maximum(1.0, np.abs(exact))
    assert np.all(~valid | (lower <= exact + slack)), float(np.max(lower - exact))
    assert np.all(~valid | (exact <= upper + slack)), float(np.max(exact - upper))
    return int(valid.sum())


def histories(rng, lo, hi, horizon):
    """A random smooth history and a random switching one, both inside [lo, hi]."""
    f1, f2 = rng.uniform(0.01, 0.2, 2) * 2 * np.pi / 10
    ph = rng.uniform(0, 2 * np.pi)
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    smooth = lambda t: mid + half * np.sin(f1 * t + ph) * np.cos(f2 * t)  # noqa: E731
    switch = lambda t: hi if np.sin(f1 * t + ph) > 0 else lo  # noqa: E731
    return smooth, switch


# -- the worst cases enclose every member ----------------------------------------------


def test_propeller_ship_under_every_kind_of_uncertainty(ship):
    unc = Uncertainty(resistance_factor=(0.9, 1.15), mass=(2.1e7, 2.4e7),
                      disturbance_force=(-5e4, 5e4), wake_fraction=(0.15, 0.22),
                      thrust_deduction=(0.15, 0.20))
    t = np.linspace(0.0, 900.0, 181)
    times, values = [0.0, 150.0, 150.0, 600.0], [70.0, 70.0, 150.0, 100.0]
    prog = fs.Programme(times, rpm_to_rev_per_s(values))  # [rev/s]
    res = ship.simulate(t=t, u0=4.0, shaft_speed=prog, uncertainty=unc)
    assert res.ok and res.uncertainty is unc

    def rpm(tt, mid):
        return float(np.interp(tt, [0, 150], [70, 70])) if mid < 150 else \
            float(np.interp(tt, [150, 600], [150, 100]))

    rng = np.random.default_rng(3)
    smooth, switch = histories(rng, -5e4, 5e4, 900)
    checked = 0
    corners = itertools.product((0.9, 1.15), (2.1e7, 2.4e7), (0.15, 0.22), (0.15, 0.20),
                                (lambda t: -5e4, lambda t: 5e4, smooth, switch))
    for k, m, w, td, d in list(corners)[::3]:
        exact = member(ship, k=k, m=m, w=w, td=td, d=d, rpm=rpm, edges=[150.0], t=t, u0=4.0)
        checked += assert_encloses(res, exact)
    for _ in range(4):  # random interior members
        k, m, w, td = rng.uniform([0.9, 2.1e7, 0.15, 0.15], [1.15, 2.4e7, 0.22, 0.20])
        exact = member(ship, k=k, m=m, w=w, td=td, d=smooth, rpm=rpm, edges=[150.0], t=t,
                       u0=4.0)
        checked += assert_encloses(res, exact)
    assert checked > 1000
    # the family's spread is wider than the linearization band alone
    plain = ship.simulate(t=t, u0=4.0, shaft_speed=prog)
    assert np.all(res.width >= plain.width - 1e-12)
    assert res.width[-1] > 10 * plain.width[-1]


def test_current_and_feedback_with_an_astern_range(boat):
    unc = Uncertainty(current=(-0.5, 0.5), resistance_factor=(0.8, 1.2), mass=(1000, 1200),
                      disturbance_force=(-30.0, 30.0))
    law = SpeedFeedback(boat, 4.0, 800.0, thrust_limits=(-1500.0, 1500.0))
    t = np.linspace(0.0, 60.0, 121)
    res = boat.simulate(law, t, [0.0, 6.0], uncertainty=unc)
    rng = np.random.default_rng(5)
    smooth_c, switch_c = histories(rng, -0.5, 0.5, 60)
    smooth_d, _ = histories(rng, -30.0, 30.0, 60)
    for i, start in enumerate([0.0, 6.0]):
        for c, d, k, m in [(lambda t: -0.5, lambda t: -30.0, 1.2, 1000.0),
                           (lambda t: 0.5, lambda t: 30.0, 0.8, 1200.0),
                           (smooth_c, smooth_d, 1.0, 1100.0), (switch_c, smooth_d, 0.9, 1050.0)]:
            exact = member(boat, k=k, m=m, c=c, d=d,
                           thrust=lambda tt, u, mid: float(law(tt, u)), t=t, u0=start)
            assert assert_encloses(res, exact, row=i) > 100


def test_nominal_is_the_mid_parameter_ship(boat):
    t = np.linspace(0.0, 30.0, 61)
    wide = boat.simulate(900.0, t, 1.0, uncertainty=Uncertainty(
        resistance_factor=(0.8, 1.2), mass=(1000.0, 1200.0), current=(-0.2, 0.4)))
    point = boat.simulate(900.0, t, 1.0, uncertainty=Uncertainty(
        resistance_factor=(1.0, 1.0), mass=(1100.0, 1100.0), current=(0.1, 0.1)))
    np.testing.assert_array_equal(wide.nominal, point.nominal)
    exact = member(boat, k=1.0, m=1100.0, c=lambda t: 0.1,
                   thrust=lambda tt, u, mid: 900.0, t=t, u0=1.0)
    ref = boat.simulate(900.0, t, 1.0, reference=True, uncertainty=Uncertainty(
        resistance_factor=(0.8, 1.2), mass=(1000.0, 1200.0), current=(-0.2, 0.4))).reference
    np.testing.assert_allclose(ref, exact, atol=1e-8)


def test_per_scenario_intervals_run_one_ship_each(boat):
    """Point intervals per scenario: each scenario is one member, and a batch equals the
    members run one by one."""
    k = np.array([0.9, 1.0, 1.1])
    m = np.array([1000.0, 1100.0, 1200.0])
    t = np.linspace(0.0, 20.0, 41)
    batch = boat.simulate(800.0, t, [1.0, 1.0, 1.0],
                            uncertainty=Uncertainty(resistance_factor=(k, k), mass=(m, m)))
    for i in range(3):
        one = boat.simulate(800.0, t, 1.0, uncertainty=Uncertainty(
            resistance_factor=(k[i], k[i]), mass=(m[i], m[i])))
        np.testing.assert_array_equal(batch.nominal[i], one.nominal)
        exact = member(boat, k=k[i], m=m[i], thrust=lambda tt, u, mid: 800.0, t=t, u0=1.0)
        assert_encloses(batch, exact, row=i)
    with pytest.raises(ParameterError, match="given for 3 scenarios"):
        boat.simulate(800.0, t, [1.0, 2.0], uncertainty=Uncertainty(resistance_factor=(k, k)))


def test_the_model_can_carry_its_uncertainty(boat):
    carried = dataclasses.replace(boat, uncertainty={"resistance_factor": [0.9, 1.1]})
    assert isinstance(carried.uncertainty, Uncertainty)
    t = np.linspace(0.0, 20.0, 21)
    a = carried.simulate(800.0, t, 1.0)
    b = boat.simulate(800.0, t, 1.0, uncertainty={"resistance_factor": [0.9, 1.1]})
    np.testing.assert_array_equal(a.lower, b.lower)
    assert np.all(a.width >= boat.simulate(800.0, t, 1.0).width)


def test_the_a_priori_band_is_not_claimed_under_interval_parameters(boat):
    """The closed-form band is the model's alone. Under the intervals of
    configs/container_ship_uncertain.yaml the bounds spread to 2.2 m/s, beyond its 0.64
    m/s, so it is NaN there; a known force keeps it."""
    ship = fs.load_model(CONFIGS / "container_ship_uncertain.yaml")
    t = np.linspace(0.0, 1500.0, 151)
    uncertain = ship.simulate(t=t, u0=0.0, shaft_speed=2.0)
    assert np.all(np.isnan(uncertain.band))
    alone = ship.simulate(t=t, u0=0.0, shaft_speed=2.0, uncertainty={})
    assert np.all(np.isfinite(alone.band)) and np.all(alone.width <= alone.band + 1e-9)
    assert uncertain.width[-1] > alone.band[-1]  # what the finite band would have hidden
    known = ship.simulate(t=t, u0=0.0, shaft_speed=2.0, uncertainty={}, disturbance=5e4)
    np.testing.assert_array_equal(known.band, alone.band)


# -- what the argument does not cover is refused ----------------------------------------


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"resistance_factor": (1.2, 0.9)}, r"resistance_factor = \[1.2, 0.9\] is inverted"),
    ({"resistance_factor": (0.0, 1.1)}, "resistance_factor .* must be > 0"),
    ({"mass": (-1.0, 1.0)}, "mass .* must be > 0"),
    ({"mass": (0.0, 1.0)}, "mass .* must be > 0"),
    ({"wake_fraction": (0.1, 1.0)}, r"wake_fraction .* must lie in \[0, 1\)"),
    ({"current": (0.1,)}, r"current must be an interval \[low, high\]"),
    ({"disturbance_force": (0.0, np.inf)}, "disturbance_force must be finite"),
])
def test_bad_intervals_are_refused(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        Uncertainty(**kwargs)


def test_combinations_the_argument_does_not_cover_are_refused(ship, boat):
    with pytest.raises(ParameterError, match="needs a propeller"):
        boat.simulate(1.0, [0, 1], 1.0, uncertainty={"thrust_deduction": (0.1, 0.2)})
    with pytest.raises(ParameterError, match="no astern range"):
        ship.simulate(1e5, [0, 1], 0.2, uncertainty={"current": (-0.5, 0.5)})
    with pytest.raises(ParameterError, match="no astern range"):
        dataclasses.replace(ship, uncertainty={"current": (-0.5, 0.5)})
    # from a start the current cannot reverse it is fine: coasting, the fastest member
    # drifts with a 0.5 m/s current, so the speed through the water stays >= 0
    res = ship.simulate(0.0, np.linspace(0, 3000, 31), 1.0,
                        uncertainty={"current": (-0.5, 0.5)})
    assert res.ok and np.all(res.upper >= 0.5) and res.lower[-1] < 0.2
    # a current that only ever slows the water relative to the ship is fine
    ship.simulate(1e5, [0, 1], 1.0, uncertainty={"current": (-0.5, 0.0)})
    with pytest.raises(ParameterError, match="unknown uncertainty key 'mas' .*'mass'"):
        Uncertainty.from_mapping({"mas": (1, 2)})
    cubic = dataclasses.replace(ship.propeller, kt=(0.5, -0.3, -0.1))
    with pytest.raises(ParameterError, match="linear K_T"):
        dataclasses.replace(ship, propeller=cubic, uncertainty={"wake_fraction": (0.1, 0.2)})


# -- a current interval's worst case needs R, or its supporting lines, to increase -----

_HUMP_K, _HUMP_A, _HUMP_W = 6632.8, 3e5, 0.4


def _humped(u):
    """A quadratic resistance with a hump at 10 m/s: it falls on about [10.1, 10.5]."""
    u = np.asarray(u, dtype=float)
    return _HUMP_K * np.abs(u) * u + _HUMP_A * np.exp(-((u - 10.0) / _HUMP_W) ** 2)


def _two_regimes():
    return [fs.Regime("a", fs.Membership("trapmf", (0, 0, 5, 8))),
            fs.Regime("b", fs.Membership("trapmf", (5, 8, 17, 17)))]


@pytest.mark.parametrize("domain", [(0.0, 17.0), (0.0, 1e4)])
def test_a_current_interval_on_a_falling_curve_is_refused_whatever_its_domain(domain):
    # found by a hostile review: the test of R's increase sampled the curve's declared
    # domain, so a wide domain hid the fall inside the speed range, and a member inside
    # the current interval ran 3.8e-2 m/s below the lower bound of a "rigorous" result
    bound = 2 * _HUMP_K * 20 + _HUMP_A * np.sqrt(2 / np.e) / _HUMP_W * 1.05  # |R'| on [0, 20]
    curve = fs.CallableResistance(_humped, domain=domain, derivative_bound=bound)
    model = fs.SurgeModel(mass=2.24e7, curve=curve, speed_range=(0.0, 17.0), tolerance=2.0,
                          regimes=_two_regimes())
    assert not curve.increasing
    with pytest.raises(ParameterError,
                       match=r"curve of model .ship. decreases near u = 10\.\d* m/s"):
        model.simulate(1e6, np.linspace(0.0, 60.0, 61), 9.5,
                       uncertainty=Uncertainty(current=(-1.0, 0.0)))
    # a known current is one member: nothing to take a worst case over
    res = model.simulate(1e6, np.linspace(0.0, 60.0, 61), 9.5,
                         uncertainty=Uncertainty(current=(-0.5, -0.5)))
    assert "current interval" not in res.rigour


def test_a_current_interval_on_a_black_box_curve_says_it_is_not_proved():
    # an increasing curve given as a callable: its increase is seen at samples only, so
    # the result encloses every member but does not call itself rigorous for the current
    curve = fs.CallableResistance(lambda u: _HUMP_K * np.abs(u) * u, domain=(-20.0, 20.0),
                                  derivative_bound=2 * _HUMP_K * 20)
    model = fs.SurgeModel(mass=2.24e7, curve=curve, speed_range=(0.0, 17.0), tolerance=0.5,
                          regimes=_two_regimes())
    t = np.linspace(0.0, 300.0, 61)
    unc = Uncertainty(current=(-1.0, 0.0))
    res = model.simulate(8e5, t, 6.0, uncertainty=unc)
    assert not res.rigorous and "current interval" in res.rigour
    for c in (-1.0, -0.6, 0.0):
        exact = member(model, c=lambda tt, c=c: c, thrust=lambda tt, u, mid: 8e5, t=t, u0=6.0)
        assert assert_encloses(res, exact) == t.size
    # the same ship as a power law: its increase is known, and the result is rigorous
    power = dataclasses.replace(model, curve=fs.PowerLaw(_HUMP_K, 2.0))
    assert fs.PowerLaw(_HUMP_K, 2.0).increasing
    assert power.simulate(8e5, t, 6.0, uncertainty=unc).rigorous


def test_which_curves_increase_by_construction():
    assert fs.PowerLaw(1.0, 2.0).increasing
    assert fs.PolynomialResistance((1.0, 0.0, 2.0)).increasing
    assert fs.TabulatedResistance([0.0, 1.0, 2.0], [0.0, 1.0, 4.0]).increasing
    assert not fs.CallableResistance(lambda u: u * abs(u), domain=(0.0, 5.0),
                                     derivative_bound=10.0).increasing


@pytest.mark.parametrize("mass, slip", [
    ((2.2e4, 2.4e4), r"smaller .*the interval in tonnes given as kg, or the mass in kg under"),
    ((2.3e8, 2.4e9), r"larger .*the mass in tonnes given as kg, or the interval in kg under")])
def test_a_mass_interval_an_order_of_magnitude_off_is_a_slip_of_units(ship, mass, slip):
    # a new user's report: tonnes given as kg made a ship 1,000 times lighter, silently
    # (the interval replaces the model's mass); the hint follows the direction
    with pytest.raises(ParameterError, match=r"times " + slip):
        ship.simulate(1e5, np.linspace(0.0, 10.0, 3), 5.0,
                      uncertainty=Uncertainty(mass=mass))
    # a loaded ship, 30 % heavier, is a ship; and so is a wide interval that holds it
    m = ship.total_mass
    for interval in ((1.2 * m, 1.4 * m), (0.5 * m, 25.0 * m)):
        assert ship.simulate(1e5, np.linspace(0.0, 10.0, 3), 5.0,
                             uncertainty=Uncertainty(mass=interval)).ok


def test_a_current_interval_on_a_curve_that_falls_just_below_the_range_is_refused():
    # a maintainer's review: the members' speeds through the water reach w = c_hi - c_lo
    # beyond the range's ends, where no line bounds R; a curve that increases on the
    # range (2, 17) m/s but has a hump at 1.3 m/s let a member fall 0.32 m/s below a
    # lower bound called rigorous
    def humped_low(u):
        u = np.asarray(u, dtype=float)
        return _HUMP_K * np.abs(u) * u + 3e5 * np.exp(-((u - 1.3) / 0.3) ** 2)

    bound = 2 * _HUMP_K * 20 + 3e5 * np.sqrt(2 / np.e) / 0.3 * 1.05
    model = fs.SurgeModel(
        mass=1e4, curve=fs.CallableResistance(humped_low, domain=(0.0, 20.0),
                                              derivative_bound=bound),
        speed_range=(2.0, 17.0), tolerance=2.0,
        regimes=[fs.Regime("a", fs.Membership("trapmf", (2, 2, 6, 9))),
                 fs.Regime("b", fs.Membership("trapmf", (6, 9, 17, 17)))])
    with pytest.raises(ParameterError, match=r"increases with speed on \[1, 18\] m/s.*"
                                             r"decreases near u = 1\.\d+ m/s"):
        model.simulate(2e4, np.linspace(0.0, 5.0, 11), 3.0,
                       uncertainty=Uncertainty(current=(-1.0, 0.0)))


def test_a_model_with_a_current_interval_builds_on_any_curve(tmp_path):
    # a maintainer's review: the check read the model's blend table before it was built,
    # so a Holtrop ship with a current interval failed with an AttributeError
    from fuzzyship.config import load_model

    text = (Path(__file__).resolve().parents[1] / "configs" / "holtrop_example.yaml").read_text()
    path = tmp_path / "holtrop_current.yaml"
    path.write_text(text + "uncertainty:\n  current: [-0.5, 0.0]\n")
    model = load_model(path)
    assert model.uncertainty.current is not None
    res = model.simulate(5e5, np.linspace(0.0, 60.0, 7), 5.0)
    assert not res.rigorous and "current interval" in res.rigour


def test_a_resistance_factor_in_percent_is_refused():
    # a user's review: (85, 115) was taken as a factor of 85 to 115 on R, with ok=True
    with pytest.raises(ParameterError, match=r"resistance_factor = \[85.0, 115.0\] exceeds "
                                             r"10: it is a factor on R, not a percentage"):
        Uncertainty(resistance_factor=(85.0, 115.0))
    Uncertainty(resistance_factor=(0.85, 1.15))  # the factor itself


def test_a_current_wider_than_the_range_is_refused_up_front():
    # a user's review: check printed a band wider than the range, and simulate warned of
    # an exit at t = 0 "through its end u = -3 m/s", an end of no range it had printed
    ship = fs.load_model(Path(__file__).resolve().parents[1] / "configs" / "container_ship.yaml")
    wide = Uncertainty(current=(-20.0, 0.0))
    with pytest.raises(ParameterError, match=r"is 20 m/s wide, wider than the "
                                             r"speed_range \[0.0, 17.0\] m/s of model"):
        ship.simulate(4e5, [0.0, 10.0], 3.0, uncertainty=wide)
