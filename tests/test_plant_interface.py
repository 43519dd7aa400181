"""The plant interface of SurgeModel: saturation in step, a known disturbance and
current in derivative/step/simulate, sampled local models, and the batched step.

References are independent of the engine: scipy's solve_ivp (DOP853, rtol 1e-12) of
the blended lines from :func:`fuzzyship.blend.evaluate` or of the exact curve, and
scipy.signal / python-control for the zero-order hold. Speeds are compared with
absolute tolerances scaled by the speed range, matrices with relative ones.
"""

from __future__ import annotations

import math
import re
import warnings

import numba
import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy import signal
from scipy.integrate import solve_ivp

from fuzzyship import blend, engine
from fuzzyship.controllers import SpeedFeedback
from fuzzyship.errors import DomainError, DomainWarning, ParameterError, PerformanceWarning
from fuzzyship.model import LINES, zoh_factor
from fuzzyship.programme import Programme, as_drive, evaluate
from fuzzyship.simulate import run_lines
from fuzzyship.uncertainty import Uncertainty, known_forcing_rows, line_rows


def _line_ode(model, line, thrust, disturbance=0.0, current=0.0):
    """``m du/dt = T + d - R_line(u - c)`` with the blend itself."""
    li = LINES.index(line)

    def rhs(_t, y):
        return (thrust + disturbance - blend.evaluate(model.table, y - current, li)) \
            / model.total_mass

    return rhs


def _solve(rhs, t_end, u0, t_eval=None):
    # max_step: DOP853 does not see the blend's kinks and would step across them
    sol = solve_ivp(rhs, (0.0, t_end), np.atleast_1d(np.asarray(u0, dtype=float)),
                    method="DOP853", rtol=1e-12, atol=1e-14 * max(1.0, np.max(np.abs(u0))),
                    t_eval=t_eval, max_step=1.0)
    assert sol.status == 0
    return sol.y


def _crossing(model, u0, thrust, dt, edge, line="nominal", disturbance=0.0, current=0.0):
    """solve_ivp's time at which the line's speed reaches ``edge`` [m/s]."""
    def hit(_t, y):
        return y[0] - edge

    hit.terminal = True
    sol = solve_ivp(_line_ode(model, line, thrust, disturbance, current), (0.0, dt), [u0],
                    method="DOP853", rtol=1e-12, atol=1e-14, events=hit)
    return float(sol.t_events[0][0])


def _reported_time(message):
    return float(re.search(r"at t = ([0-9.eE+-]+) s into the step", message).group(1))


# -- 1. saturation in step -----------------------------------------------------------------


LEAVING = [  # (u0 [m/s], thrust [N], dt [s], the end it crosses)
    (0.05, -1e6, 2.0, "low"),
    (16.9, 5e6, 10.0, "high"),
    (16.0, 5e6, 300.0, "high"),
]


@pytest.mark.parametrize("u0, thrust, dt, end", LEAVING)
def test_step_raises_at_the_step_that_leaves(ship, u0, thrust, dt, end):
    lo, hi = ship.speed_range
    edge = lo if end == "low" else hi
    with pytest.raises(DomainError) as info:
        ship.step(u0, thrust, dt)
    message = str(info.value)
    for part in (f"u = {u0!r} m/s", f"thrust = {thrust!r} N", f"dt = {dt!r} s",
                 "speed_range [0.0, 17.0] m/s", "on_exit='clip'", f"reached {edge!r} m/s"):
        assert part in message, (part, message)
    # the reported crossing time is the solution's, not a step-end interpolation
    assert _reported_time(message) == pytest.approx(_crossing(ship, u0, thrust, dt, edge),
                                                    rel=1e-7)
    # and the array path refuses it too, naming the element
    with pytest.raises(DomainError, match=r"1 of 2 elements left it; the first, at index \(1,\)"):
        ship.step(np.array([5.0, u0]), np.array([4e5, thrust]), dt)


@pytest.mark.parametrize("u0, thrust, dt, end", LEAVING)
def test_clip_and_warn_hold_the_speed_at_the_end_crossed(ship, u0, thrust, dt, end):
    lo, hi = ship.speed_range
    edge = lo if end == "low" else hi
    assert ship.step(u0, thrust, dt, on_exit="clip") == edge
    with pytest.warns(DomainWarning, match=f"reached {edge!r} m/s") as record:
        assert ship.step(u0, thrust, dt, on_exit="warn") == edge
    assert record[0].filename == __file__  # points at the caller
    out = ship.step(np.array([u0, 5.0]), np.array([thrust, 4e5]), dt, on_exit="clip")
    assert out[0] == edge
    assert out[1] == ship.step(5.0, 4e5, dt)  # the others are untouched, bit for bit
    with pytest.warns(DomainWarning, match="1 of 2 elements"):
        ship.step(np.array([u0, 5.0]), np.array([thrust, 4e5]), dt, on_exit="warn")


def test_clip_is_the_saturated_solution_of_the_step(ship):
    """Holding the speed at the end from the exit on, the projected ODE, gives the end:
    the exact solution is monotone and does not come back within the step."""
    u0, thrust, dt = 16.0, 5e6, 300.0
    _, hi = ship.speed_range
    t = np.linspace(0.0, dt, 301)
    path = _solve(_line_ode(ship, "nominal", thrust), dt, u0, t)[0]
    assert np.all(np.diff(path) > 0)
    assert path[-1] > hi  # so the silent result was above the range
    assert ship.step(u0, thrust, dt, on_exit="clip") == hi


def test_clipped_steps_keep_a_chain_inside_the_range(ship):
    lo, hi = ship.speed_range
    u, path = 15.0, []
    for _ in range(20):
        u = ship.step(u, 5e6, 20.0, on_exit="clip")
        path.append(u)
    assert max(path) == hi and all(lo <= x <= hi for x in path)
    # at the end and still pushed outward: every further step reports the exit at t = 0
    with pytest.raises(DomainError, match=r"reached 17.0 m/s at t = 0 s"):
        ship.step(u, 5e6, 20.0)
    # held at rest by the line's own resistance at rest, it stays there, without an exit
    for line in LINES:
        assert ship.step(lo, float(ship.thrust_for_speed(lo, line)), 10.0, line) == lo


def test_step_rejects_an_unknown_on_exit(ship):
    for bad in ("clamp", None, 1):
        with pytest.raises(ParameterError,
                           match=r"on_exit must be one of \('raise', 'clip', 'warn'\), got"):
            ship.step(5.0, 4e5, 0.1, on_exit=bad)
        with pytest.raises(ParameterError, match="on_exit must be one of"):
            ship.step(np.array([5.0]), 4e5, 0.1, on_exit=bad)


def test_without_an_exit_step_is_unchanged(ship):
    """Inside the range the three modes return the same speed, bit for bit."""
    u = np.linspace(1.0, 16.0, 7)
    T = np.linspace(1e5, 1e6, 7)
    ref = ship.step(u, T, 5.0)
    for mode in ("clip", "warn"):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            assert np.array_equal(ship.step(u, T, 5.0, on_exit=mode), ref)
            assert ship.step(5.0, 4e5, 0.1, on_exit=mode) == ship.step(5.0, 4e5, 0.1)


# -- 2. disturbance and current ----------------------------------------------------------


def test_derivative_with_disturbance_and_current(boat):
    lo, hi = boat.speed_range
    m = boat.total_mass
    for line in LINES:
        li = LINES.index(line)
        for u, T, d, c in [(2.0, 300.0, -50.0, 0.4), (-1.0, -100.0, 20.0, -0.7),
                           (8.0, 1500.0, 0.0, 1.5)]:
            want = (T + d - float(blend.evaluate(boat.table, u - c, li))) / m
            got = boat.derivative(0.0, u, T, line, disturbance=d, current=c)
            assert got == pytest.approx(want, rel=1e-14, abs=1e-16)
        u = np.array([2.0, -1.0, 8.0])
        d = np.array([-50.0, 20.0, 0.0])
        c = np.array([0.4, -0.7, 1.5])
        want = (300.0 + d - blend.evaluate(boat.table, u - c, li)) / m
        assert_allclose(boat.derivative(0.0, u, 300.0, line, disturbance=d, current=c), want,
                        rtol=1e-14)
    # without them: bit for bit the old formula
    assert boat.derivative(0.0, 2.0, 300.0) == (300.0 - float(
        blend.blend_eval(boat.table.data, boat.table.index, 0, 2.0)[0])) / m
    # the range applies to the speed through the water
    with pytest.raises(DomainError, match=r"u - current = -3.5 m/s \(the speed through"):
        boat.derivative(0.0, -2.5, 0.0, current=1.0)
    with pytest.raises(DomainError, match=r"u - current = 10.5 m/s is outside"):
        boat.derivative(0.0, np.array([9.5]), 0.0, current=-1.0)
    assert np.isfinite(boat.derivative(0.0, 10.5, 0.0, current=1.0))  # 9.5 m/s through it
    with pytest.raises(ParameterError, match="disturbance and current must be finite"):
        boat.derivative(0.0, 1.0, 0.0, disturbance=math.nan)


@pytest.mark.parametrize("line", LINES)
def test_step_with_disturbance_and_current_matches_solve_ivp(ship, boat, line):
    cases = [(ship, 5.0, 4e5, 60.0, -1e5, -0.4), (ship, 12.0, 1e6, 300.0, 2e5, 0.3),
             (boat, 1.0, 300.0, 30.0, -40.0, 0.8), (boat, -1.5, -50.0, 20.0, 30.0, -0.6)]
    for model, u0, T, dt, d, c in cases:
        lo, hi = model.speed_range
        ref = _solve(_line_ode(model, line, T, d, c), dt, u0)[0, -1]
        got = model.step(u0, T, dt, line, disturbance=d, current=c)
        direction = blend.WIDENING[LINES.index(line)]
        if direction:
            # a bound comes back widened by its margin, outward: 1.5e-6 m/s at most
            # here, for the 300 s step (many integration steps' error estimates)
            assert 0.0 <= direction * (got - ref) <= 1e-7 * (hi - lo), (model.name, u0)
        else:
            assert got == pytest.approx(ref, abs=1e-8 * (hi - lo)), (model.name, u0)
        arr = model.step(np.array([u0, u0]), T, dt, line, disturbance=np.array([d, 0.0]),
                         current=np.array([c, 0.0]))
        assert arr[0] == got  # per element, the same kernel as the scalar path
        assert arr[1] == model.step(u0, T, dt, line)


def test_step_with_a_current_saturates_at_the_shifted_range(ship):
    """With a current c the lines hold for u - c in the range, so u in [lo + c, hi + c]."""
    lo, hi = ship.speed_range
    c = -0.5
    assert ship.step(16.4, 5e6, 60.0, current=c, on_exit="clip") == hi + c
    with pytest.raises(DomainError, match=r"the speed through the water u - current reached "
                                          r"17.0 m/s"):
        ship.step(16.4, 5e6, 60.0, current=c)
    # 16.6 m/s over ground is 17.1 m/s through the water: refused at the start
    with pytest.raises(DomainError, match="u - current = 17.1"):
        ship.step(16.6, 0.0, 1.0, current=c)
    # and a speed above hi is fine against a following current
    assert ship.step(17.2, 0.0, 10.0, current=0.5) < 17.2


def test_step_disturbance_defaults_are_bit_for_bit(ship):
    u = np.linspace(1.0, 16.0, 5)
    assert np.array_equal(ship.step(u, 5e5, 3.0, disturbance=0.0, current=0.0),
                          ship.step(u, 5e5, 3.0))
    assert ship.step(5.0, 4e5, 0.1, disturbance=0.0, current=0.0) == ship.step(5.0, 4e5, 0.1)
    # a disturbance is a force added to the thrust
    assert ship.step(5.0, 3e5, 7.0, disturbance=1e5) == pytest.approx(
        ship.step(5.0, 4e5, 7.0), abs=1e-12 * 17)


def test_known_forcing_rows_equal_shifted_line_rows(ship):
    unc = Uncertainty(resistance_factor=(0.9, 1.1), disturbance_force=(-5e4, 5e4),
                      current=(-0.5, 0.0))
    d, c = np.array([1e4, -2e4]), np.array([-0.1, 0.05])
    want = line_rows(ship, unc.shifted(d, c))
    got = known_forcing_rows(line_rows(ship, unc), d[:, None], c[:, None])
    assert_allclose(got, want, rtol=1e-15, atol=0)
    assert got.flags.c_contiguous and got.flags.writeable
    point = unc.shifted(None, 0.2)
    assert_allclose(point.current, (-0.3, 0.2), rtol=1e-15)
    assert np.array_equal(point.disturbance_force, unc.disturbance_force)
    fresh = Uncertainty().shifted(3.0, None)
    assert fresh.disturbance_force == (3.0, 3.0) and fresh.current is None
    with pytest.raises(ParameterError, match="current must be a finite number"):
        Uncertainty().shifted(None, math.inf)


def _exact(model, thrust, t, u0, disturbance, current):
    """The exact ship ``m du/dt = T + d - R(u - c)`` (``model.curve``)."""
    def rhs(_t, y):
        return (thrust + disturbance - model.curve(y - current)) / model.total_mass

    return _solve(rhs, float(t[-1]), u0, t)[0]


@pytest.mark.parametrize("d, c", [(-2e5, -0.3), (1.5e5, 0.4), (0.0, -0.5), (3e5, 0.0)])
def test_simulate_with_disturbance_and_current(ship, d, c):
    lo, hi = ship.speed_range
    t = np.linspace(0.0, 900.0, 91)
    u0, T = 4.0, 1e6
    res = ship.simulate(T, t, u0, disturbance=d, current=c, reference=True)
    assert res.ok and np.all(res.valid)
    nominal = _solve(_line_ode(ship, "nominal", T, d, c), t[-1], u0, t)[0]
    assert_allclose(res.nominal, nominal, rtol=0, atol=1e-8 * (hi - lo))
    exact = _exact(ship, T, t, u0, d, c)
    assert np.all(res.lower <= exact) and np.all(exact <= res.upper)
    assert_allclose(res.reference, exact, rtol=0, atol=1e-9 * (hi - lo))
    # the forcing matters: without it the exact ship is outside these bounds
    plain = _exact(ship, T, t, u0, 0.0, 0.0)
    assert np.any((plain < res.lower) | (plain > res.upper))


def test_simulate_forcing_combines_with_the_uncertainty(ship):
    unc = Uncertainty(resistance_factor=(0.95, 1.05), disturbance_force=(-5e4, 5e4),
                      current=(-0.2, 0.0))
    t = np.linspace(0.0, 900.0, 91)
    u0, T, d, c = 6.0, 8e5, -1e5, -0.3
    res = ship.simulate(T, t, u0, uncertainty=unc, disturbance=d, current=c)
    assert res.ok
    for k in (0.95, 1.05):
        for dd in (-5e4, 5e4):
            for cc in (-0.2, 0.0):
                def rhs(_t, y, k=k, dd=dd, cc=cc):
                    return (T + d + dd - k * ship.curve(y - c - cc)) / ship.total_mass

                exact = _solve(rhs, t[-1], u0, t)[0]
                assert np.all(res.lower <= exact) and np.all(exact <= res.upper), (k, dd, cc)


def test_simulate_forcing_per_scenario(boat):
    t = np.linspace(0.0, 60.0, 31)
    u0 = np.array([0.5, 2.0, -1.0])
    d = np.array([-30.0, 0.0, 50.0])
    c = np.array([0.8, -0.5, -1.0])
    res = boat.simulate(400.0, t, u0, disturbance=d, current=c)
    assert res.ok
    for i in range(3):
        one = boat.simulate(400.0, t, float(u0[i]), disturbance=float(d[i]),
                            current=float(c[i]))
        assert_allclose(res.nominal[i], one.nominal, rtol=0, atol=1e-12)
        assert_allclose(res.lower[i], one.lower, rtol=0, atol=1e-12)
        assert_allclose(res.upper[i], one.upper, rtol=0, atol=1e-12)
        exact = _exact(boat, 400.0, t, float(u0[i]), d[i], c[i])
        assert np.all(res.lower[i] <= exact) and np.all(exact <= res.upper[i])
    with pytest.raises(ParameterError, match=r"disturbance must be a number or shape \(3,\)"):
        boat.simulate(400.0, t, u0, disturbance=[1.0, 2.0])
    with pytest.raises(ParameterError, match=r"current must be a number \[m/s\], got shape"
                                             r" \(2,\)$"):
        boat.simulate(400.0, t, 1.0, current=[0.1, 0.2])  # not a history: no hint
    with pytest.raises(ParameterError, match=r"current must be a number \[m/s\], got shape"
                                             r".*within bounds is Uncertainty\(current="):
        boat.simulate(400.0, t, 1.0, current=np.full(t.size, 0.1))
    with pytest.raises(ParameterError, match=r"added to the thrust samples .* Uncertainty\("
                                             r"disturbance_force="):
        boat.simulate(400.0, t, 1.0, disturbance=np.ones(t.size))


def test_simulate_without_forcing_is_bit_for_bit(ship):
    t = np.linspace(0.0, 600.0, 61)
    a = ship.simulate(1e6, t, 5.0)
    b = ship.simulate(1e6, t, 5.0, disturbance=0.0, current=0.0)
    for name in ("nominal", "lower", "upper"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_simulate_with_a_current_checks_the_speed_through_the_water(ship):
    t = np.linspace(0.0, 600.0, 61)
    with pytest.raises(DomainError, match=r"u0 - current = -0.25 m/s is outside"):
        ship.simulate(1e6, t, 0.25, current=0.5)
    # exits use the shifted range: full thrust against a head current of 0.5 m/s pushes
    # the speed through the water past 17 m/s once the ship passes 16.5 m/s over ground
    # (R(17.5 m/s) is about 2.03 MN: the speed through the water settles above 17 m/s)
    with pytest.warns(DomainWarning, match="upper speed of scenario 0 left"):
        res = ship.simulate(2.1e6, np.linspace(0.0, 600.0, 601), 15.5, current=-0.5)
    assert not res.ok
    assert {e.trajectory for e in res.exits} >= {"upper"}
    # valid exactly while the upper bound is at most 16.5 m/s, not 17 m/s
    assert np.all(res.upper[res.valid] <= 16.5)
    first_invalid = int(np.argmin(res.valid))
    assert 16.5 < res.upper[first_invalid] < 16.52


# -- 3. sampled local models ---------------------------------------------------------------


def _augmented(local):
    """(A, [B, affine...], C, [D, 0...]): the affine terms as inputs of constant 1."""
    affine = [[local.affine, local.affine_lower_speed, local.affine_upper_speed]]
    return (local.A, np.hstack([local.B, affine]), local.C, np.hstack([local.D, [[0, 0, 0]]]))


def _check_against(discrete, ad, bd, dt):
    assert discrete.dt == dt
    assert_allclose(discrete.A, ad, rtol=1e-12, atol=0)
    assert_allclose(discrete.B, bd[:, :1], rtol=1e-12, atol=0)
    assert_allclose([discrete.affine, discrete.affine_lower_speed, discrete.affine_upper_speed],
                    bd[0, 1:], rtol=1e-12, atol=0)
    assert np.array_equal(discrete.C, [[1.0]]) and np.array_equal(discrete.D, [[0.0]])


@pytest.mark.parametrize("dt", [0.1, 5.0, 120.0])
def test_local_models_zoh_match_scipy(ship, dt):
    continuous = ship.local_models()
    sampled = ship.local_models(dt=dt)
    assert len(sampled) == len(continuous) == len(ship.rules)
    for c, d in zip(continuous, sampled, strict=True):
        assert c.dt is None
        ad, bd, _, _, _ = signal.cont2discrete(_augmented(c), dt, method="zoh")
        _check_against(d, ad, bd, dt)
        assert (d.regime, d.interval) == (c.regime, c.interval)


def test_local_models_zoh_match_python_control(ship):
    ct = pytest.importorskip("control")
    dt = 2.5
    for c, d in zip(ship.local_models(), ship.local_models(dt=dt), strict=True):
        sys = ct.c2d(ct.ss(*_augmented(c)), dt, method="zoh")
        _check_against(d, np.asarray(sys.A), np.asarray(sys.B), dt)


@pytest.mark.parametrize("u0", [0.5, 5.0, 9.3, 16.0])
@pytest.mark.parametrize("line", LINES)
def test_linearize_zoh_matches_scipy(ship, u0, line):
    dt = 3.0
    c = ship.jacobian(u0, line)
    d = ship.jacobian(u0, line, dt=dt)
    ad, bd, _, _, _ = signal.cont2discrete(_augmented(c), dt, method="zoh")
    _check_against(d, ad, bd, dt)


def test_stepping_the_sampled_model_matches_the_affine_ode(ship):
    dt = 20.0
    rule = 7
    c = ship.local_models()[rule]
    d = ship.local_models(dt=dt)[rule]
    thrusts = np.linspace(2e5, 9e5, 12)
    a, b, f = float(c.A[0, 0]), float(c.B[0, 0]), c.affine
    u, ref = 3.0, 3.0
    for T in thrusts:
        u = float(d.A[0, 0]) * u + float(d.B[0, 0]) * T + d.affine
        ref = _solve(lambda _t, y, T=T: a * y + b * T + f, dt, ref)[0, -1]
        assert u == pytest.approx(ref, rel=1e-10)


def test_zoh_factor_is_stable_near_zero():
    assert zoh_factor(0.0, 2.0) == 2.0
    for x in (1e-20, 1e-12, 1e-6, -1e-6, 1e-3):
        dt = 2.0
        series = dt * (1 + x / 2 + x * x / 6 + x ** 3 / 24)
        assert zoh_factor(x / dt, dt) == pytest.approx(series, rel=1e-15)
    assert zoh_factor(-0.01, 30.0) == pytest.approx((math.exp(-0.3) - 1) / -0.01, rel=1e-14)


def test_sampled_models_refuse_a_bad_dt(ship):
    for bad in (0.0, -1.0, math.nan, math.inf, "1", True):
        with pytest.raises(ParameterError, match="dt must be"):
            ship.local_models(dt=bad)
        with pytest.raises(ParameterError, match="dt must be"):
            ship.jacobian(5.0, dt=bad)
    with pytest.raises(ParameterError, match="already sampled with dt = 1.0 s"):
        ship.jacobian(5.0, dt=1.0).discretize(2.0)


# -- 4. the batched step ---------------------------------------------------------------------


def test_parallel_step_equals_the_serial_one(ship):
    rng = np.random.default_rng(3)
    n = 2 * engine.PARALLEL_STEP_MIN
    u = rng.uniform(0.5, 16.5, n)
    T = rng.uniform(-2e5, 4e6, n)
    out = ship.step(u, T, 30.0, on_exit="clip")
    serial = np.array([ship.step(float(x), float(y), 30.0, on_exit="clip")
                       for x, y in zip(u, T, strict=True)])
    assert np.array_equal(out, serial)
    assert np.any(out == 17.0)  # some left and were held at the end


def test_step_all_three_lines_in_one_call(ship):
    rng = np.random.default_rng(4)
    n = 500
    u = np.stack([rng.uniform(1.0, 16.0, n)] * 3)
    T = rng.uniform(1e5, 1e6, n)
    both = ship.step(u, T, 0.5, line=[["nominal"], ["lower_bound"], ["upper_bound"]])
    assert both.shape == (3, n)
    for k, line in enumerate(LINES):
        assert np.array_equal(both[k], ship.step(u[k], T, 0.5, line=line)), line
    assert np.all(both[1] < both[0]) and np.all(both[0] < both[2])
    with pytest.raises(ParameterError, match=r"line must be one of .* got 'secant'"):
        ship.step(u[:, :3], T[:3], 0.5, line=[["nominal"], ["secant"], ["upper_bound"]])
    with pytest.raises(ParameterError, match="must broadcast together"):
        ship.step(u[:, :3], T[:4], 0.5)



def test_step_compiles_one_signature_per_kernel(ship):
    """Ints, lists, read-only and broadcast inputs reuse the compiled kernels."""
    ship.step(5.0, 4e5, 0.1)
    ship.step(np.array([5.0, 6.0]), 4e5, 0.1)
    ship.step(np.full(engine.PARALLEL_STEP_MIN, 5.0), 4e5, 0.1)
    kernels = (engine.step_one, engine.step_many, engine.step_many_parallel)
    before = [len(k.signatures) for k in kernels]
    frozen = np.linspace(1.0, 16.0, 4)
    frozen.flags.writeable = False
    ship.step(5, 400000, 1)
    ship.step([5, 6], 400000, 1, line="lower_bound")
    ship.step(frozen.reshape(4, 1), frozen[:3] * 1e5, 0.1, disturbance=1e4, current=-0.1)
    ship.step(np.full((2, engine.PARALLEL_STEP_MIN), 5.0), 4e5, 1,
              line=[["lower_bound"], ["upper_bound"]])
    assert [len(k.signatures) for k in kernels] == before


# -- 5. simulate holds a trajectory at the range end it crossed ------------------------------


@numba.njit
def _njit_ramp(t, u):
    """5 MN easing off to zero at 300 s and astern beyond: out past the top, then back."""
    return 5e6 * (1.0 - t / 300.0)


def _python_ramp(t, u):
    return 5e6 * (1.0 - t / 300.0) + 0.0 * u  # numpy: called with arrays


def _python_scalar_only(t, u):
    return 5e6 if t < 200.0 else -1e6  # fails on arrays: called one trajectory at a time


def _held_reference(model, t, u0, line, *, thrust=None, shaft_speed=None, disturbance=0.0,
                    current=0.0):
    """solve_ivp (DOP853, rtol 1e-11) of one line's saturated dynamics, independent of
    the engine: ``m du/dt = F(t, u) + d - R_line(u - c)`` on ``[lo, hi] + c``; at an end
    (a terminal event) the speed is held while the rate there points outward, and it
    restarts when the rate turns inward (the first such time, by bisection on a fine grid).
    The force is :func:`fuzzyship.programme.evaluate`'s, each programme segment solved on
    its own (one-sided at corners); ``max_step`` 1 s keeps a step from straddling a kink of
    the blend by much. Returns the speeds at ``t`` and the first time an end is reached.
    """
    drive = as_drive(model, thrust, shaft_speed, t, None)
    lo, hi = np.add(model.speed_range, current)
    scale = max(1.0, abs(lo), abs(hi))
    corners = drive.stops[(drive.stops > t[0]) & (drive.stops < t[-1])]
    edges = np.concatenate([[t[0]], np.unique(corners), [t[-1]]])

    def rate(tt, u, within):
        f = float(np.ravel(evaluate(drive, model, tt, np.array([u]), within,
                                    current=current))[0])
        return (f + disturbance - float(blend.evaluate(model.table, u - current, line))) \
            / model.total_mass

    def up(_t, y, _w):
        return y[0] - hi

    def down(_t, y, _w):
        return y[0] - lo

    up.terminal = down.terminal = True
    up.direction, down.direction = 1, -1
    out = np.empty(len(t))
    out[0] = u0
    now, u, held, k, first = float(t[0]), float(u0), 0, 0, math.inf
    while now < t[-1]:
        a, b = edges[k], edges[k + 1]
        within = 0.5 * (a + b)
        if not held and u in (lo, hi) and (u == hi) == (rate(now, u, within) > 0):
            held = 1 if u == hi else -1
            first = min(first, now)
        if held:
            grid = np.linspace(now, b, 2001)
            inward = np.flatnonzero([held * rate(x, u, within) < 0 for x in grid])
            stop = b
            if inward.size:
                stop, start = grid[inward[0]], grid[max(inward[0] - 1, 0)]
                while start < 0.5 * (start + stop) < stop:
                    mid = 0.5 * (start + stop)
                    if held * rate(mid, u, within) < 0:
                        stop = mid
                    else:
                        start = mid
                held = 0
            out[(t > now) & (t <= stop)] = u
        else:
            sol = solve_ivp(lambda tt, y, w: [rate(tt, y[0], w)], (now, b), [u],
                            method="DOP853", rtol=1e-11,
                            atol=1e-13 * scale, events=(up, down), dense_output=True,
                            max_step=1.0, args=(within,))
            assert sol.status >= 0
            stop = float(sol.t[-1])
            inside = (t > now) & (t <= stop)
            if inside.any():
                out[inside] = sol.sol(t[inside])[0]
            if sol.status == 1:
                held = 1 if len(sol.t_events[0]) else -1
                u = hi if held > 0 else lo
                first = min(first, stop)
            else:
                u = float(sol.y[0, -1])
        now = stop
        if now >= b:
            k += 1
    return out, first


def _assert_held_like_the_reference(model, res, t, u0, drive, scenario=None):
    """Each line of ``res`` (of ``scenario``) against :func:`_held_reference`: the nominal
    to its numerical margin plus 2e-8 of the range, and exactly at the end wherever the
    reference is held there; each bound on its side of its line's reference, by at most
    its margin. Returns the lines' first exit times from the reference."""
    lo, hi = model.speed_range
    tol = 2e-8 * (hi - lo)
    pick = (lambda a: a) if scenario is None else (lambda a: a[scenario])
    margin = pick(res.numerical_margin)
    c = drive.get("current", 0.0)
    firsts = {}
    for k, name in enumerate(("nominal", "lower", "upper")):
        ref, firsts[name] = _held_reference(model, t, u0, k, **drive)
        got = pick(getattr(res, name))
        if name == "nominal":
            # within the engine's own error allowance (the margin it widens bounds by)
            assert np.all(np.abs(got - ref) <= tol + margin), np.max(np.abs(got - ref) - margin)
            at_end = (ref == lo + c) | (ref == hi + c)
            assert np.all(got[at_end] == ref[at_end])
        elif name == "lower":
            assert np.all(got <= ref + tol) and np.all(got >= ref - margin - tol), name
        else:
            assert np.all(got >= ref - tol) and np.all(got <= ref + margin + tol), name
        assert np.all(np.isfinite(got))
    return firsts


HOLDING = {  # drive (simulate's keywords), start speed [m/s]
    "constant thrust past the top": ({"thrust": 5e6}, 15.0),
    "a jump back down releases at the corner": (
        {"thrust": Programme([0, 200, 200, 400], [5e6, 5e6, 2e5, 2e5])}, 15.0),
    "a ramp back down releases inside a segment": (
        {"thrust": Programme([0, 100, 300], [5e6, 5e6, -1e6])}, 15.0),
    "astern past the bottom, then a jump ahead": (
        {"thrust": Programme([0, 150, 150, 400], [-1e6, -1e6, 1e6, 1e6])}, 2.0),
    "astern past the bottom, then a ramp ahead": (
        {"thrust": Programme([0, 100, 400], [-1e6, -1e6, 2e6])}, 2.0),
    "a compiled njit law": ({"thrust": _njit_ramp}, 15.0),
    "a python callable": ({"thrust": _python_ramp}, 15.0),
    "a python callable taking floats": ({"thrust": _python_scalar_only}, 15.0),
    "a propeller astern, then ahead": (
        {"shaft_speed": Programme([0, 100, 300], [-5 / 3, -5 / 3, 2.0]), "disturbance": -5e4},
        2.0),
    # a reference ramped back down from the top (between two kinks of the blend)
    "speed feedback with a disturbance": ({"thrust": "feedback", "disturbance": 2e5}, 15.0),
    "a current shifts the top": (
        {"thrust": Programme([0, 200, 200, 400], [5e6, 5e6, 2e5, 2e5]), "current": 0.5,
         "disturbance": -1e5}, 15.0),
    "a current shifts the bottom": (
        {"thrust": Programme([0, 150, 300], [-1e6, -1e6, 1e6]), "current": 0.5}, 2.0),
}


def _drive(ship, drive):
    if drive.get("thrust") == "feedback":
        law = SpeedFeedback(ship, Programme([0, 200, 300], [17.0, 17.0, 16.0]), 1e5,
                            thrust_limits=(-1e6, 4e6))
        drive = dict(drive, thrust=law)
    return drive


@pytest.mark.parametrize("case", list(HOLDING))
def test_simulate_clip_holds_at_the_end_like_the_reference(ship, case):
    drive, u0 = HOLDING[case]
    drive = _drive(ship, drive)
    t = np.linspace(0.0, 400.0, 161)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # 'clip' is silent
        warnings.simplefilter("ignore", PerformanceWarning)  # the float-only callable
        res = ship.simulate(t=t, u0=u0, on_exit="clip", **drive)
    firsts = _assert_held_like_the_reference(ship, res, t, u0, drive)
    # every line that reached an end is reported once, when it got there
    assert {e.trajectory for e in res.exits} == {k for k, v in firsts.items() if v < math.inf}
    assert res.exits and not res.ok
    for e in res.exits:
        assert e.time == pytest.approx(firsts[e.trajectory], abs=1e-6 * t[-1])
    first = min(e.time for e in res.exits if e.trajectory != "nominal")
    assert_array_equal(res.valid, t < first)
    # and the default 'warn' is the same run, with a warning
    with pytest.warns(DomainWarning, match="held at the end it crossed"):
        warned = ship.simulate(t=t, u0=u0, **drive)
    for name in ("nominal", "lower", "upper", "numerical_margin"):
        assert_array_equal(getattr(warned, name), getattr(res, name))
    assert warned.exits == res.exits


def test_simulate_raise_still_raises_for_a_bound(ship):
    t = np.linspace(0.0, 100.0, 11)
    with pytest.raises(DomainError, match="upper speed of scenario 0 left the speed range"):
        ship.simulate(5e6, t, 15.0, on_exit="raise")
    with pytest.raises(ParameterError, match=r"on_exit must be one of \('warn', 'clip', 'raise'"):
        ship.simulate(5e6, t, 15.0, on_exit="extrapolate")


def test_a_start_at_the_end_pushed_outward_is_held_from_the_start(ship):
    lo, hi = ship.speed_range
    t = np.linspace(0.0, 100.0, 11)
    res = ship.simulate(5e6, t, hi, on_exit="clip")
    assert np.all(res.nominal == hi)
    assert {e.trajectory: e.time for e in res.exits}["nominal"] == pytest.approx(0.0, abs=1e-12)
    res = ship.simulate(-1e6, t, lo, on_exit="clip")
    assert np.all(res.nominal == lo) and np.all(res.upper >= lo)


@pytest.mark.parametrize("case", ["a ramp back down releases inside a segment",
                                  "astern past the bottom, then a ramp ahead",
                                  "a python callable"])
def test_held_final_and_summary_agree_with_all(ship, case):
    drive, u0 = HOLDING[case]
    t = np.linspace(0.0, 400.0, 161)
    full, final, summary = (ship.simulate(t=t, u0=u0, on_exit="clip", outputs=o, **drive)
                            for o in ("all", "final", "summary"))
    assert final.exits == full.exits == summary.exits
    # the same clocks: the same unwidened nominal, and bounds at least as wide
    assert final.final.nominal == full.nominal[-1] == summary.final.nominal
    assert final.final.lower <= full.lower[-1] and final.final.upper >= full.upper[-1]
    assert summary.minimum.nominal == full.nominal.min()
    assert summary.maximum.nominal == full.nominal.max()
    assert summary.minimum.lower <= full.lower.min()
    assert summary.maximum.upper >= full.upper.max()
    assert full.lower.min() - summary.minimum.lower <= summary.numerical_margin + 1e-12
    assert summary.maximum.upper - full.upper.max() <= summary.numerical_margin + 1e-12


@pytest.mark.parametrize("thrust", [
    np.array([5e6, -1e6, 6e5, 3e6]),
    Programme([0, 150, 150, 400], [[5e6, 5e6, 2e5, 2e5], [-1e6, -1e6, 1e6, 1e6],
                                   [6e5, 6e5, 6e5, 6e5], [3e6, 3e6, -1e6, -1e6]]),
    _njit_ramp,
    _python_ramp,
], ids=["constants", "programme rows", "njit", "python"])
def test_held_scenarios_equal_their_one_by_one_runs(ship, thrust):
    """Each scenario of a batch is held exactly as it is run alone, bit for bit, while
    the others go on; and each agrees with its own reference."""
    u0 = np.array([15.0, 2.0, 8.0, 16.5])
    t = np.linspace(0.0, 400.0, 81)
    batch = ship.simulate(thrust, t, u0, on_exit="clip")
    assert {e.scenario for e in batch.exits} >= ({0, 1} if np.ndim(thrust) else {0, 3})
    for i in range(u0.size):
        if isinstance(thrust, Programme):
            own = Programme(thrust.times, thrust.values[i])
        else:
            own = thrust[i] if np.ndim(thrust) else thrust
        one = ship.simulate(own, t, u0[i], on_exit="clip")
        for name in ("nominal", "lower", "upper"):
            assert_array_equal(getattr(batch, name)[i], getattr(one, name), name)
        assert [(e.trajectory, e.time) for e in batch.exits if e.scenario == i] == \
            [(e.trajectory, e.time) for e in one.exits]
        if i < 2:
            _assert_held_like_the_reference(ship, batch, t, u0[i], {"thrust": own}, i)


@pytest.mark.parametrize("u0, thrust, dt", [(16.0, 5e6, 300.0), (16.9, 5e6, 10.0),
                                             (0.05, -1e6, 2.0), (5.0, 4e5, 30.0)])
def test_step_clip_agrees_with_simulate_clip(ship, u0, thrust, dt):
    """One step of a constant thrust and the same run of simulate hold at the same end."""
    res = ship.simulate(thrust, np.array([0.0, dt]), u0, on_exit="clip")
    lo, hi = ship.speed_range
    stepped = ship.step(u0, thrust, dt, on_exit="clip")
    if res.exits:
        assert stepped == res.nominal[-1] and stepped in (lo, hi)
    else:
        assert stepped == pytest.approx(res.nominal[-1], abs=1e-9 * (hi - lo))
    # the bounds' lines: step's 'lower_bound' line (the upper resistance line) is
    # simulate's lower speed
    margin = res.numerical_margin[-1]
    for line, got in (("lower_bound", res.lower[-1]), ("upper_bound", res.upper[-1])):
        one = ship.step(u0, thrust, dt, line, on_exit="clip")
        assert abs(got - one) <= margin + 1e-9 * (hi - lo), line


def _drives(ship):
    return [as_drive(ship, thrust, shaft_speed, T_OUT, 3) for thrust, shaft_speed in [
        (np.array([1e6, 1.2e6, 5e5]), None),
        (Programme([0, 100, 100, 400], [1e6, 1e6, 3e5, 1.2e6]), None),
        (None, np.linspace(1.0, 5 / 3, T_OUT.size)[None]),  # 60 to 100 rpm [rev/s]
        (SpeedFeedback(ship, 12.0, 5e5, thrust_limits=(0.0, 3e6)), None),
        (_njit_sine, None),
        (_python_sine, None),
    ]]


T_OUT = np.linspace(0.0, 600.0, 121)


@numba.njit
def _njit_sine(t, u):
    return 1e6 + 5e5 * np.sin(t / 50.0)


def _python_sine(t, u):
    return 1e6 + 5e5 * np.sin(t / 50.0) - 1e4 * u


@pytest.mark.parametrize("mode", [engine.OUT_ALL, engine.OUT_SUMMARY, engine.OUT_FINAL])
def test_without_an_exit_holding_changes_nothing(ship, mode):
    """Without an exit the engine's results with holding are those without, bit for bit
    (the path simulate took before it held), for every kind of force and output."""
    u0 = np.array([5.0, 9.0, 14.0])
    for drive in _drives(ship):
        held = run_lines(ship, drive, T_OUT, u0, mode=mode, hold=True)
        free = run_lines(ship, drive, T_OUT, u0, mode=mode, hold=False)
        assert not np.isfinite(held[2][..., 4]).any(), drive.label  # no exit
        for a, b in zip(held, free, strict=True):
            if a is not None:
                assert_array_equal(a, b, drive.label)
