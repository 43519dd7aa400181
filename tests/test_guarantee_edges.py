"""The guarantee on the input paths a hostile review broke (issue 13).

References are ``solve_ivp`` (DOP853, rtol 1e-12) on the exact curve, restarted at every
discontinuity of the thrust, each piece evaluating the thrust one-sided. A bound may miss
the reference by ``SLACK * max(1, |u|)`` for the reference's own error, and nothing more.

* With declared ``breakpoints`` and ``max_step`` a callable thrust that jumps, pulses or
  oscillates fast between outputs is enclosed; without them the result never claims
  rigour (``result.rigorous`` is False), and with them neither (the engine cannot see
  inside a callable; docs/margin.md §7).
* The proved margin (docs/margin.md) encloses the exact solution on programmes with
  jumps and ramps, including linear resistance, where the lines leave no gap, in a seeded
  random search; such runs are ``rigorous``. rpm and SpeedFeedback are enclosed (with the
  estimate) and not claimed rigorous.
* Chattering, a huge ``dt``, complex inputs, bad callables and zero scenarios give the
  stated results.
"""

from __future__ import annotations

import dataclasses
import time
import types
import warnings
from pathlib import Path

import numba
import numpy as np
import pytest

from fuzzyship import engine
from fuzzyship.config import load_model
from fuzzyship.controllers import SpeedFeedback
from fuzzyship.curves import CallableResistance, PowerLaw
from fuzzyship.errors import LawValueError, ParameterError, PerformanceWarning, UnitsWarning
from fuzzyship.membership import Membership
from fuzzyship.model import Regime, SurgeModel
from fuzzyship.montecarlo import monte_carlo
from fuzzyship.programme import Programme
from fuzzyship.propulsion import rpm_to_rev_per_s
from fuzzyship.simulate import _rigour, nominal_only
from helpers import restarted_solution

SLACK = 1e-11
CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def boat(exponent=2.0, coefficient=20.0, tolerance=0.2):
    """R = c u^e on [0, 10] m/s, 1100 kg, two overlapping trapezoids."""
    return SurgeModel(
        mass=1000.0, added_mass=100.0, curve=PowerLaw(coefficient, exponent),
        speed_range=(0.0, 10.0), tolerance=tolerance,
        regimes=[Regime("slow", Membership("trapmf", (0, 0, 3, 5))),
                 Regime("fast", Membership("trapmf", (3, 5, 10, 10)))])


@pytest.fixture(scope="module")
def linear():
    """Linear resistance (exponent 1): the supporting lines are R itself, no gap."""
    return boat(1.0, 200.0)


@pytest.fixture(scope="module")
def quadratic():
    return boat(2.0)


def exact(model, force, t, u0, edges=()):
    """The exact speed at ``t`` from ``u0`` under ``force(t, u, mid)`` [N], restarted at
    every time in ``edges``; each piece evaluates the force at its own midpoint ``mid``
    when it needs to know which side of a jump it is on."""
    m, curve = model.total_mass, model.curve

    def rate(tt, u, mid):
        return (force(tt, u, mid) - float(curve(max(u, 0.0)))) / m

    return restarted_solution(rate, t, u0, edges, pieces=8)


def violations(res, ref) -> int:
    slack = SLACK * np.maximum(1.0, np.abs(ref))
    return int(np.sum(res.lower > ref + slack) + np.sum(ref > res.upper + slack))


# -- 1-3: callables between outputs -------------------------------------------------------


def jump(tt, u):
    """1.2 kN that drops to 0.3 kN at 3.3 s and rises to 1.5 kN at 7.1 s."""
    return np.where(tt < 3.3, 1200.0, np.where(tt < 7.1, 300.0, 1500.0)) + 0.0 * u


def pulse(tt, u):
    """A ship at its steady speed under 800 N, thrust tripled for 2 s from 40 s."""
    return np.where((tt >= 40.0) & (tt < 42.0), 2400.0, 800.0) + 0.0 * u


OMEGA = 2 * np.pi / 0.5  # a 0.5 s period: every output of a 1 s grid sees one phase


def periodic(tt, u):
    return 800.0 + 600.0 * np.cos(OMEGA * tt) + 0.0 * u


def piecewise(f, edges):
    """The reference force: ``f`` evaluated at ``t`` but on the side of the piece that
    contains ``mid`` (so the end of a piece sees the value from inside)."""
    edges = np.asarray(edges, float)

    def force(tt, u, mid):
        k = np.searchsorted(edges, mid)
        lo = edges[k - 1] if k > 0 else -np.inf
        hi = edges[k] if k < edges.size else np.inf
        inner = min(max(tt, np.nextafter(lo, np.inf)), np.nextafter(hi, -np.inf))
        return float(f(np.array(inner), np.array(u)))
    return force


@pytest.mark.parametrize("model_name", ["linear", "quadratic"])
def test_a_callable_that_jumps_between_outputs(request, model_name):
    model = request.getfixturevalue(model_name)
    t = np.linspace(0.0, 10.0, 3)
    u0 = np.array([1.0, 4.0, 6.5])
    declared = model.simulate(jump, t, u0, breakpoints=[3.3, 7.1], max_step=0.5)
    bare = model.simulate(jump, t, u0)
    assert not declared.rigorous and "cannot see inside" in declared.rigour
    assert not bare.rigorous and "cannot see inside" in bare.rigour
    for i, start in enumerate(u0):
        ref = exact(model, piecewise(jump, [3.3, 7.1]), t, start, [3.3, 7.1])
        assert violations(types.SimpleNamespace(lower=declared.lower[i],
                                                upper=declared.upper[i]), ref) == 0


def test_a_pulse_between_outputs_is_seen_once_declared(quadratic):
    model = quadratic
    u_steady = model.equilibrium_speed(800.0)
    t = np.array([0.0, 100.0])
    declared = model.simulate(pulse, t, u_steady, breakpoints=[40.0, 42.0], max_step=5.0)
    ref = exact(model, piecewise(pulse, [40.0, 42.0]), t, u_steady, [40.0, 42.0])
    assert violations(declared, ref) == 0
    assert declared.upper[-1] - u_steady > 1e-3  # the pulse is in the bounds
    bare = model.simulate(pulse, t, u_steady)
    assert not bare.rigorous and not declared.rigorous


def test_a_fast_periodic_thrust_is_not_aliased_with_max_step(quadratic):
    model = quadratic
    t = np.linspace(0.0, 20.0, 21)
    declared = model.simulate(periodic, t, 3.0, breakpoints=[], max_step=0.5 / 16)
    ref = exact(model, lambda tt, u, mid: float(periodic(tt, u)), t, 3.0,
                np.arange(0.5, 20.0, 0.5))
    assert violations(declared, ref) == 0
    assert not model.simulate(periodic, t, 3.0).rigorous


def test_an_njit_jump_is_one_sided_at_a_declared_breakpoint(linear):
    @numba.njit
    def law(tt, u):
        return 1200.0 if tt < 3.3 else 300.0

    t = np.linspace(0.0, 10.0, 3)
    res = linear.simulate(law, t, 2.0, breakpoints=[3.3], max_step=1.0)
    ref = exact(linear, piecewise(lambda tt, u: np.where(tt < 3.3, 1200.0, 300.0), [3.3]), t,
                2.0, [3.3])
    assert violations(res, ref) == 0
    assert not res.rigorous and "cannot see inside" in res.rigour


# -- breakpoints and max_step ---------------------------------------------------------------


def test_max_step_bounds_every_step(quadratic):
    t = np.array([0.0, 50.0])
    res = quadratic.simulate(800.0, t, 2.0, max_step=0.5)
    assert np.all(res.steps >= 100)


def test_breakpoints_per_scenario_are_pooled(quadratic):
    t = np.linspace(0.0, 10.0, 3)
    u0 = np.array([1.0, 2.0])
    ragged = quadratic.simulate(jump, t, u0, breakpoints=[[3.3], [3.3, 7.1]])
    square = quadratic.simulate(jump, t, u0, breakpoints=np.array([[3.3, 7.1], [7.1, 3.3]]))
    np.testing.assert_array_equal(ragged.lower, square.lower)


@pytest.mark.parametrize("kwargs, match", [
    ({"max_step": 0.0}, "max_step must be finite and > 0"),
    ({"max_step": np.inf}, "max_step must be finite and > 0"),
    ({"max_step": "1"}, "max_step must be a number"),
    ({"max_step": 1 + 1j}, "max_step must be real"),
    ({"breakpoints": [[[1.0]]]}, "breakpoints must be 1-D"),
    ({"breakpoints": [np.nan]}, "breakpoints must be finite"),
    ({"breakpoints": [1j]}, "breakpoints must be real"),
])
def test_bad_declarations_are_refused(quadratic, kwargs, match):
    with pytest.raises(ParameterError, match=match):
        quadratic.simulate(800.0, np.linspace(0, 10, 3), 2.0, **kwargs)


# -- the proved margin ---------------------------------------------------------------------


def random_programme(rng, horizon, top):
    """Corners with ramps and true jumps (a time given twice)."""
    k = int(rng.integers(2, 5))
    times = np.sort(rng.uniform(0.0, horizon, k))
    times = np.concatenate([[0.0], times, [horizon]])
    jumps = rng.random(times.size) < 0.4
    jumps[[0, -1]] = False
    times = np.sort(np.concatenate([times, times[jumps]]))
    values = rng.uniform(0.0, top, times.size)
    return Programme(times, values)


def test_the_proved_margin_encloses_programmes_in_a_random_search():
    rng = np.random.default_rng(13)
    models = [boat(1.0), boat(1.0, 55.0), boat(1.5, 30.0), boat(2.0)]
    cases = checked = 0
    tic = time.perf_counter()
    for case in range(240):
        model = models[case % len(models)]
        horizon = float(rng.uniform(5.0, 60.0))
        top = float(model.curve(9.0))
        prog = random_programme(rng, horizon, top)
        t = np.sort(np.concatenate([[0.0, horizon], rng.uniform(0.0, horizon, 6)]))
        t = np.unique(t)
        u0 = float(rng.uniform(0.2, 9.0))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = model.simulate(prog, t, u0, on_exit="clip")
        if not res.ok:
            continue
        assert res.rigorous, res.rigour
        edges = np.unique(prog.times)
        ref = exact(model, lambda tt, u, mid, prog=prog, edges=edges: float(
            prog(np.clip(tt, *_piece(edges, mid)))), t, u0, edges)
        assert violations(res, ref) == 0, (case, float(np.max(res.lower - ref)),
                                           float(np.max(ref - res.upper)))
        cases += 1
        checked += t.size
    assert cases >= 150
    assert time.perf_counter() - tic < 60.0


def _piece(edges, mid):
    k = np.searchsorted(edges, mid)
    lo = edges[k - 1] if k > 0 else -np.inf
    hi = edges[k] if k < edges.size else np.inf
    return np.nextafter(lo, np.inf), np.nextafter(hi, -np.inf)


def test_the_proved_margin_is_used_and_stays_small(linear):
    prog = Programme([0.0, 5.0, 5.0, 30.0], [900.0, 900.0, 150.0, 600.0])
    t = np.linspace(0.0, 30.0, 31)
    res = linear.simulate(prog, t, 1.0)
    assert res.rigorous and res.rigour == ""
    assert 0.0 < float(np.max(res.numerical_margin)) < 1e-5


def test_shaft_speed_and_feedback_are_enclosed_and_proved(ship):
    # docs/margin.md §8-§9: the propeller at a shaft-speed programme and SpeedFeedback
    # now carry the proved margin (tests/test_margin_forces.py checks the enclosure)
    t = np.linspace(0.0, 300.0, 31)
    rpm = ship.simulate(shaft_speed=Programme([0.0, 100.0, 100.0, 300.0],
                                              rpm_to_rev_per_s([80.0, 80.0, 120.0, 120.0])),
                        t=t, u0=6.0)
    assert rpm.rigorous and rpm.rigour == ""
    law = SpeedFeedback(ship, 9.0, 2e5, thrust_limits=(0.0, 1.5e6))
    fb = ship.simulate(law, t, 6.0)
    assert fb.rigorous and fb.rigour == ""


def test_an_uncertified_curve_is_not_rigorous(linear):
    black_box = dataclasses.replace(linear, curve=CallableResistance(linear.curve))
    assert not black_box.certified
    assert black_box.proof_gaps and "not certified" in black_box.proof_gaps[0]
    assert linear.proof_gaps == ()
    drive = types.SimpleNamespace(python=None, kind=engine.FORCE_PROGRAMME, label="thrust")
    res = np.ones((3, 1, len(engine.RESULT_FIELDS)))
    assert "not certified" in _rigour(black_box, drive, False, False, res)
    assert _rigour(linear, drive, False, False, res) == ""
    # and a whole run says so
    t = np.linspace(0.0, 10.0, 11)
    assert not black_box.simulate(100.0, t, 1.0).rigorous
    assert linear.simulate(100.0, t, 1.0).rigorous


# -- 4: chattering, huge dt, complex inputs, bad callables, zero scenarios -------------------


def test_bang_bang_feedback_is_reported_as_chattering(ship):
    t = np.linspace(0.0, 300.0, 31)
    tic = time.perf_counter()
    with pytest.raises(ParameterError, match=r"chatters.*u = 9\.3.*hysteresis.*rate-limit"):
        ship.simulate(lambda tt, u: np.where(u < 9.3, 8e5, 0.0), t, np.array([9.0, 8.0]))
    assert time.perf_counter() - tic < 10.0


@pytest.mark.parametrize("dt", [1e6, 1e12, 1e300])
def test_a_huge_step_returns_the_settled_speed_promptly(ship, dt):
    ship.step(5.0, 4e5, 1.0)
    tic = time.perf_counter()
    speed = ship.step(5.0, 4e5, dt)
    assert time.perf_counter() - tic < 1.0
    assert speed == pytest.approx(ship.equilibrium_speed(4e5), rel=1e-7)
    np.testing.assert_allclose(ship.step(np.array([5.0, 3.0]), 4e5, dt), speed, rtol=1e-7)


@pytest.mark.parametrize("call", [
    lambda m, t: m.simulate(1e6, t + 0j, 5.0),
    lambda m, t: m.simulate(1e6, t, 5.0 + 0j),
    lambda m, t: m.simulate(np.full(t.size, 1e6 + 0j), t, 5.0),
    lambda m, t: m.simulate(shaft_speed=np.full(t.size, 1.5 + 1j), t=t, u0=5.0),
    lambda m, t: m.simulate(1e6, t, np.array([5.0 + 0j])),
    lambda m, t: m.simulate(Programme([0.0, 10.0], [1e6 + 1j, 1e6]), t, 5.0),
    lambda m, t: m.simulate(1e6, t, 5.0, disturbance=1j),
    lambda m, t: m.step(np.array([5.0 + 0j]), 1e5, 1.0),
    lambda m, t: m.step(np.array([5.0]), np.array([1e5 + 1j]), 1.0),
    lambda m, t: m.step(5.0, 1e5 + 0j, 1.0),
])
def test_complex_inputs_are_refused(ship, call):
    with pytest.raises(ParameterError, match="real"):
        call(ship, np.linspace(0.0, 10.0, 3))


@pytest.mark.parametrize("value, match", [
    ("abc", r"returned 'abc' at t = 0\.0 s"),
    (np.ones(3), r"returned shape \(3,\) at t = 0\.0 s"),
    (1e6 + 1j, r"returned \(1000000\+1j\) at t = 0\.0 s"),
    (np.nan, r"non-finite value at t = 0\.0 s"),
    (None, r"returned None at t = 0\.0 s"),
])
@pytest.mark.parametrize("u0", [5.0, np.array([5.0, 6.0])])
def test_a_bad_callable_is_named_with_the_time(ship, value, match, u0):
    def law(tt, u):
        return value

    with pytest.raises(ParameterError, match=match + r".*'law'|'law'.*" + match):
        ship.simulate(law, np.linspace(0.0, 10.0, 3), u0)


def test_a_callable_that_raises_is_named_with_the_time(ship):
    def law(tt, u):
        if np.any(np.asarray(tt) > 2.0):
            raise RuntimeError("boom")
        return 1e6 + 0.0 * u

    with pytest.raises(ParameterError, match=r"'law' raised RuntimeError: boom at t = [\d.]+ s"):
        ship.simulate(law, np.linspace(0.0, 10.0, 3), np.array([5.0, 6.0]))


@pytest.mark.parametrize("result", [1j, "x"])
def test_a_bad_njit_return_is_named(ship, result):
    if result == "x":
        @numba.njit
        def law(tt, u):
            return "x"
    else:
        @numba.njit
        def law(tt, u):
            return 1j * tt
    with pytest.raises(ParameterError, match=r"'law' returned .* at t = 0\.0 s"):
        ship.simulate(law, np.linspace(0.0, 10.0, 3), 5.0)


@pytest.mark.parametrize("outputs", ["all", "summary", "final"])
def test_zero_scenarios_on_every_input_path(ship, outputs):
    t = np.linspace(0.0, 10.0, 11)
    u0 = np.zeros(0)
    paths = [dict(thrust=1e6), dict(thrust=np.zeros(0)), dict(thrust=np.full((1, 11), 1e6)),
             dict(thrust=np.zeros((0, 11))),
             dict(thrust=Programme([0.0, 5.0, 5.0, 10.0], [1e6, 1e6, 0.0, 0.0])),
             dict(shaft_speed=1.5), dict(shaft_speed=Programme([0.0, 10.0], [4 / 3, 2.0])),
             dict(thrust=lambda tt, u: 1e6 + 0.0 * u),
             dict(thrust=SpeedFeedback(ship, 9.0, 2e5))]
    for kwargs in paths:
        res = ship.simulate(t=t, u0=u0, outputs=outputs, **kwargs)
        assert res.final.nominal.shape == (0,) and res.final.lower.shape == (0,)
        if outputs == "all":
            assert res.lower.shape == (0, t.size)
    assert ship.step(np.zeros(0), 1e5, 1.0).shape == (0,)


# -- callables with state, and shaft-speed feedback laws ----------------------------------


def _integrating_pi(mass, limit=1.2e6):
    """The first PI a new user wrote: a closure that integrates the speed error itself
    (a review: it ran with ok=True and a final speed of 6.65 against the 10 m/s a PI
    stepped by hand reaches)."""
    state = {"integral": 0.0, "t": 0.0}

    def pi(t, u):
        dt = t - state["t"]
        state["t"] = t
        state["integral"] = state["integral"] + (10.0 - u) * dt
        return np.clip(0.1 * mass * (10.0 - u) + 0.0025 * mass * state["integral"], 0.0, limit)

    return pi


@pytest.mark.parametrize("u0", [0.0, np.zeros(3), np.linspace(0.0, 8.0, 20)],
                         ids=["scalar", "three", "twenty"])
def test_a_thrust_law_with_state_is_refused(ship, u0):
    t = np.linspace(0.0, 600.0, 61)
    pi = _integrating_pi(ship.total_mass)
    with pytest.raises(ParameterError, match=r"thrust callable 'pi' is not a function of "
                       r"\(t, u\) alone: .* must keep no state between calls .* model\.step"):
        ship.simulate(pi, t, u0)
    rng = np.random.default_rng(3)
    with pytest.raises(ParameterError, match=r"not a function of \(t, u\) alone.*random"):
        ship.simulate(lambda tt, u: 5e5 + 1e4 * rng.standard_normal(np.shape(u)), t, u0)
    calls = []

    def counting(tt, u):  # a law of (t, u) that also logs its calls: stateless
        calls.append(1)
        return np.minimum(2e6 * (10.0 - np.asarray(u)), 1.5e6)

    res = ship.simulate(counting, t, u0)
    assert res.ok and len(calls) > 6
    # a hostile review's laws: one that resets itself at t = 0, one that raises above
    # 15 m/s, both with an integrator, are refused; one pure up to its last bits (an
    # iteration warm-started from its last value) runs; one that clips its argument in
    # place leaves the start speeds as they were
    pi = _integrating_pi(ship.total_mass)

    def resets(tt, u):
        if np.all(np.asarray(tt) == 0.0):
            pi.__closure__[0].cell_contents.update(integral=0.0, t=0.0)
        return pi(tt, u)

    def partial_table(tt, u):
        if np.any(np.asarray(u) > 15.0):
            raise ValueError("beyond the table")
        return pi(tt, u)

    for law in (resets, partial_table):
        with pytest.raises(ParameterError, match="is not a function of"):
            ship.simulate(law, t, u0)
    last = {"value": 1.0}

    def warm_started(tt, u):
        last["value"] = float(np.nextafter(last["value"], 2.0))  # the last bits move
        return (1e6 - 4e3 * np.asarray(u) ** 2) * last["value"] / last["value"]

    assert ship.simulate(warm_started, t, u0).ok
    start = np.minimum(np.array(np.atleast_1d(u0), dtype=float) + 12.0, 16.0)

    def in_place(tt, u):
        u = np.asarray(u)
        if u.ndim:
            np.minimum(u, 10.0, out=u)
        return 8e5 + 0.0 * u

    # (the engine's own arrays it changes too: only the start is the probe's)
    ran = ship.simulate(in_place, t, start if np.ndim(u0) else float(start[0]),
                        on_exit="clip")
    np.testing.assert_array_equal(np.atleast_2d(ran.nominal)[:, 0], start)
    # nominal_only, the tuner's inner loop, refuses it too (a maintainer's review: it
    # ran into "more than 200000 steps")
    with pytest.raises(ParameterError, match=r"not a function of \(t, u\) alone"):
        nominal_only(ship, _integrating_pi(ship.total_mass), t, u0)
    # a law that needs one time at a time is probed the same way, with floats
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PerformanceWarning)  # called one by one: slow
        res = ship.simulate(lambda tt, u: 9e5 if tt < 300.0 else 4e5, t, u0)
        assert res.ok
        with pytest.raises(ParameterError, match=r"'<lambda>' is not a function of \(t, u\)"):
            scalar_pi = _integrating_pi(ship.total_mass)
            ship.simulate(lambda tt, u: float(scalar_pi(float(tt), float(u))), t, u0)


def test_a_shaft_speed_feedback_law_is_enclosed(ship):
    # a new user's review: shaft_speed=f(t, u) failed with an error naming
    # 'PropellerThrust'; a law of (t, u) now drives the propeller, as thrust=f(t, u)
    prop = ship.propeller
    top = prop.max_shaft_speed

    def governor(tt, u):  # [rev/s]
        return np.clip(0.5 * (10.0 - np.asarray(u)) + 1.8, 0.0, top)

    t = np.linspace(0.0, 900.0, 91)
    res = ship.simulate(shaft_speed=governor, t=t, u0=2.0)
    assert res.ok and not res.rigorous  # a user's callable: an estimated margin
    exact = restarted_solution(
        lambda tt, u, mid: (float(prop.net_thrust(u, governor(tt, u))) - float(ship.curve(u)))
        / ship.total_mass, t, 2.0, rtol=1e-11, atol=1e-13)
    assert np.all(res.lower - SLACK <= exact) and np.all(exact <= res.upper + SLACK)
    same = ship.simulate(lambda tt, u: prop.net_thrust(u, governor(tt, u)), t, 2.0)
    np.testing.assert_array_equal(res.nominal, same.nominal)
    # a programme of time alone is still one; the user's function is named in errors
    assert ship.simulate(shaft_speed=lambda tt: 2.0 + 0.0 * np.asarray(tt), t=t, u0=2.0).ok

    def broken(tt, u):
        raise RuntimeError("sensor offline")

    with pytest.raises(ParameterError, match=r"shaft-speed callable 'broken' raised "
                       r"RuntimeError: sensor offline"):
        ship.simulate(shaft_speed=broken, t=t, u0=2.0)
    # the propeller's thrust function of a law needs the speed
    thrust = prop.thrust_function(governor)
    assert thrust.feedback and float(thrust(10.0, 3.0)) == float(
        prop.net_thrust(3.0, governor(10.0, 3.0)))
    with pytest.raises(ParameterError, match=r"a feedback law n\(t, u\): give the speed"):
        thrust.shaft_speed_at(10.0)


def test_a_shaft_speed_callable_is_refused_where_the_propeller_s_intervals_act(ship):
    # a hostile review: a callable shaft speed ran the propeller in Python, without the
    # wake and thrust-deduction intervals or the current's inflow, and its bounds missed
    # the member with w = 0.15, t = 0.20 by 0.33 m/s with ok=True
    uncertain = load_model(CONFIGS / "container_ship_uncertain.yaml")
    t = np.linspace(0.0, 1500.0, 151)
    calls = []

    def law(tt, u):
        calls.append(tt)
        return 2.0 + 0.0 * np.asarray(u)

    match = r"shaft-speed callable 'law': with a .* bounds would miss members of the family"
    for call in (lambda: uncertain.simulate(shaft_speed=law, t=t, u0=0.0),
                 lambda: nominal_only(uncertain, shaft_speed=law, t=t, u0=0.0),
                 lambda: ship.simulate(shaft_speed=law, t=t, u0=1.0, current=-0.5),
                 lambda: monte_carlo(ship, [0.0, 1500.0], u0=np.zeros(3), shaft_speed=law,
                                     params={"wake_fraction": [0.10, 0.184, 0.30]})):
        with pytest.raises(ParameterError, match=match):
            call()
    # refused before the statelessness probe calls a user's law some 200 times
    assert calls == []
    # the same shaft speed as a constant is compiled, with the intervals, and enclosed
    res = uncertain.simulate(shaft_speed=2.0, t=t, u0=0.0)
    prop = uncertain.propeller
    for w, ded in ((0.15, 0.20), (0.22, 0.15)):
        member = dataclasses.replace(prop, wake_fraction=w, thrust_deduction=ded)
        for k, m, c in ((0.9, 0.97, 0.0), (1.1, 1.03, -0.5)):
            iv, mass = uncertain.uncertainty, m * uncertain.total_mass
            assert iv.resistance_factor[0] <= k <= iv.resistance_factor[1]  # members
            assert iv.current[0] <= c <= iv.current[1] and iv.mass[0] <= mass <= iv.mass[1]
            exact = restarted_solution(
                lambda tt, u, mid, member=member, k=k, mass=mass, c=c:
                (float(member.net_thrust(u - c, 2.0)) - k * float(uncertain.curve(u - c)))
                / mass, t, 0.0, rtol=1e-11, atol=1e-13)
            assert np.all(res.lower - SLACK <= exact) and np.all(exact <= res.upper + SLACK)
    # and without any of them, the callable runs (a plain ship, no current)
    assert ship.simulate(shaft_speed=law, t=t, u0=1.0).ok


def _sampled_pi(period):
    """A digital PI, sampled once per ``period`` [s] and held in between: the usual way
    to write one, and a law of state (a control engineer's review: it ran with ok=True
    and its lower bound ended above its upper one)."""
    state = {"k": -1, "integral": 0.0, "thrust": 0.0}

    def pi(t, u):
        k = int(t // period)
        if k > state["k"]:
            error = 10.0 - u
            state.update(k=k, integral=state["integral"] + error * period)
            state["thrust"] = min(max(2e6 * error + 2e4 * state["integral"], 0.0), 1.5e6)
        return state["thrust"]

    return pi


@pytest.mark.parametrize("outputs", ["all", "final"])
def test_a_sampled_controller_is_refused_by_the_probe_or_by_its_crossed_bounds(ship, outputs,
                                                                                monkeypatch):
    t = np.linspace(0.0, 1500.0, 1501)
    with pytest.raises(ParameterError, match="is not a function of"):
        ship.simulate(_sampled_pi(1.0), t, 0.0, outputs=outputs)
    # where the probe does not see it (here: switched off), the crossed bounds do
    import fuzzyship.simulate as simulate_module

    monkeypatch.setattr(simulate_module, "check_stateless", lambda *args: None)
    with pytest.raises(ParameterError, match=r"the lower bound \(.* m/s\) ended above the "
                       r"upper bound .* bounds nothing. .* keeps a state between calls"):
        ship.simulate(_sampled_pi(50.0), t, 0.0, outputs=outputs)
    # a pure law is untouched by the check
    assert ship.simulate(lambda tt, u: np.clip(2e6 * (10.0 - u), 0.0, 1.5e6), t, 0.0,
                         outputs=outputs).ok


def test_a_callable_shaft_speed_in_rpm_is_held_at_the_limit_with_a_question(ship):
    t = np.linspace(0.0, 100.0, 11)
    with pytest.warns(UnitsWarning, match=r"returned 120\.0 rev/s .* 10 or more times "
                      r"max_shaft_speed .* if it is in rpm, convert it with rpm_to_rev_per_s"):
        res = ship.simulate(t=t, u0=0.0, shaft_speed=lambda tt: 120.0 + 0.0 * tt)
    held = ship.simulate(t=t, u0=0.0, shaft_speed=ship.propeller.max_shaft_speed)
    np.testing.assert_allclose(res.nominal, held.nominal, rtol=1e-9)


def test_a_shaft_speed_law_s_bad_value_names_the_time_once(ship):
    # our own check inside the propeller names the time; the engine's context adds the
    # speed only (a typed error, errors.LawValueError, not the message's text, says so)
    t = np.linspace(0.0, 100.0, 11)
    for law, what in ((lambda tt, u: np.nan * u, "a non-finite value nan"),
                      (lambda tt, u: "x", "'x' at t")):
        with pytest.raises(LawValueError) as info:
            ship.simulate(shaft_speed=law, t=t, u0=np.array([1.0, 2.0]))
        message = str(info.value)
        assert message.startswith("shaft-speed callable '<lambda>' (at u = 1.0 m/s): "
                                  "shaft-speed law returned "), message
        assert what in message and message.count("t = ") == 1, message
