"""Speed controllers from the local models: pole placement, scheduling, PDC, bounds."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from fuzzyship.config import load_model
from fuzzyship.controllers import (
    PropellerLimits,
    ScheduledPI,
    SpeedFeedback,
    pdc_gains,
    pi_gains,
)
from fuzzyship.errors import DomainError, ParameterError
from fuzzyship.programme import Programme
from helpers import restarted_solution

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "container_ship.yaml"


@pytest.fixture(scope="module")
def ship():
    """Son & Nomoto container ship with its propeller (configs/container_ship.yaml)."""
    return load_model(CONFIG)


def _pi_loop_matrix(local, kp, ki):
    """State matrix of ``[u, z]`` under ``T = kp (r - u) + ki z``, ``z' = r - u``."""
    a, b = float(local.A[0, 0]), float(local.B[0, 0])
    return np.array([[a - b * kp, b * ki], [-1.0, 0.0]])


# -- pole placement ------------------------------------------------------------------


@pytest.mark.parametrize(("w", "zeta"), [(0.02, 1.0), (0.05, 0.7)])
def test_pi_gains_place_the_poles(ship, w, zeta):
    for local in ship.local_models()[::5]:
        kp, ki = pi_gains(local, w, zeta)
        poles = np.sort_complex(np.linalg.eigvals(_pi_loop_matrix(local, kp, ki)))
        wanted = np.sort_complex(np.roots([1.0, 2 * zeta * w, w * w]))
        np.testing.assert_allclose(poles, wanted, atol=1e-9 * w)


def test_pi_gains_closed_form(ship):
    # k_p = 2 zeta w m - a and k_i = w^2 m for A = -a/m, B = 1/m
    rule, local = ship.rules[10], ship.local_models()[10]
    kp, ki = pi_gains(local, 0.03, 0.9)
    m = ship.total_mass
    assert kp == pytest.approx(2 * 0.9 * 0.03 * m - rule.slope, rel=1e-12)
    assert ki == pytest.approx(0.03**2 * m, rel=1e-12)


def test_pi_gains_refuses_bad_arguments(ship):
    local = ship.local_models()[0]
    with pytest.raises(ParameterError, match="natural_frequency must be finite and > 0"):
        pi_gains(local, 0.0)
    with pytest.raises(ParameterError, match="damping must be finite and > 0"):
        pi_gains(local, 0.1, -1.0)

    class TwoStates:
        A = np.eye(2)
        B = np.ones((2, 1))

    with pytest.raises(ParameterError, match=r"expected A of shape \(1, 1\)"):
        pi_gains(TwoStates(), 0.1)


# -- scheduling ----------------------------------------------------------------------


def test_scheduled_gains_are_the_rule_weight_blend(ship):
    rng = np.random.default_rng(3)
    pi = ScheduledPI(ship, rng.normal(size=len(ship.rules)), rng.normal(size=len(ship.rules)))
    u = np.linspace(*ship.speed_range, 4001)
    h = ship.rule_weights(u)
    kp, ki = pi.gains(u)
    np.testing.assert_allclose(kp, pi.proportional @ h, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ki, pi.integral @ h, rtol=0, atol=1e-12)
    # the scalar fast path agrees with the array path
    for x in (0.0, 5.5, 6.5, 7.9, 17.0):
        assert pi.gains(x) == pytest.approx(tuple(g[0] for g in pi.gains(np.array([x]))),
                                            abs=1e-12)


def test_from_poles_schedules_per_rule_gains(ship):
    pi = ScheduledPI.from_poles(ship, 0.02, 1.0)
    for k, local in enumerate(ship.local_models()):
        assert (pi.proportional[k], pi.integral[k]) == pytest.approx(pi_gains(local, 0.02))
    assert not pi.proportional.flags.writeable


def test_pi_holds_the_reference_at_equilibrium(ship):
    pi = ScheduledPI.from_poles(ship, 0.02, 1.0, thrust_limits=PropellerLimits(ship.propeller),
                                tracking_time=50.0)
    assert pi.thrust(10.0, 10.0, 0.0) == pytest.approx(float(ship.thrust_for_speed(10.0)))
    assert pi.integrator_rate(10.0, 10.0, 0.0) == 0.0


def test_anti_windup_bleeds_the_integrator_when_saturated(ship):
    limits = (0.0, 2.0e6)
    free = ScheduledPI.from_poles(ship, 0.02, thrust_limits=limits)
    aw = ScheduledPI.from_poles(ship, 0.02, thrust_limits=limits, tracking_time=20.0)
    # far below the reference: the demand saturates high
    assert aw.thrust(15.0, 5.0, 0.0) == 2.0e6
    assert free.integrator_rate(15.0, 5.0, 0.0) == pytest.approx(10.0)
    assert aw.integrator_rate(15.0, 5.0, 0.0) < 10.0


def test_scheduled_pi_refuses_bad_arguments(ship):
    n = len(ship.rules)
    with pytest.raises(ParameterError, match=f"expected {n} values, received 3"):
        ScheduledPI(ship, [1.0, 2.0, 3.0], np.ones(n))
    with pytest.raises(ParameterError, match="needs every integral gain > 0"):
        ScheduledPI(ship, np.ones(n), np.zeros(n), tracking_time=10.0)
    with pytest.raises(ParameterError, match="thrust_limits must be finite with low < high"):
        ScheduledPI(ship, np.ones(n), np.ones(n), thrust_limits=(1.0, -1.0))
    with pytest.raises(ParameterError, match="thrust_limits must be None, a pair"):
        ScheduledPI(ship, np.ones(n), np.ones(n), thrust_limits="full ahead")


# -- static feedback and guaranteed closed-loop bounds --------------------------------


def test_speed_feedback_law(ship):
    fb = SpeedFeedback(ship, 12.0, 4.0e5)
    r12 = float(ship.thrust_for_speed(12.0))
    assert fb(0.0, 12.0) == pytest.approx(r12, rel=1e-15)
    np.testing.assert_allclose(fb(0.0, np.array([11.0, 13.0])), [r12 + 4e5, r12 - 4e5])
    limited = SpeedFeedback(ship, 12.0, 4.0e5, thrust_limits=PropellerLimits(ship.propeller))
    top = float(ship.propeller.net_thrust(0.0, ship.propeller.max_shaft_speed))
    assert limited(0.0, 0.0) == pytest.approx(min(r12 + 12 * 4e5, top))
    moving = SpeedFeedback(ship, lambda t: 8.0 + t / 100.0, 1.0e5)
    assert moving(200.0, 10.0) == pytest.approx(float(ship.thrust_for_speed(10.0)))


def test_speed_feedback_time_constant(ship):
    fb = SpeedFeedback.from_time_constant(ship, 12.0, 40.0)
    # closed loop linearized at u_ref: du/dt = -(R_nom' + K)/m du
    rate = (float(ship.resistance_derivative(12.0)) + fb.gain) / ship.total_mass
    assert 1.0 / rate == pytest.approx(40.0, rel=1e-12)
    with pytest.raises(ParameterError, match="slower than the open-loop time constant"):
        SpeedFeedback.from_time_constant(ship, 12.0, 1e4)


def test_speed_feedback_refuses_bad_arguments(ship):
    with pytest.raises(ParameterError, match="gain must be finite and >= 0"):
        SpeedFeedback(ship, 12.0, -1.0)
    with pytest.raises(DomainError, match="reference = 20.0 m/s is outside"):
        SpeedFeedback(ship, 20.0, 1.0)


def test_feedback_bounds_enclose_the_true_ship_and_shrink(ship):
    # comparison principle with state feedback T = f(t, u): bounds stay rigorous
    t = np.linspace(0.0, 1200.0, 1201)
    fb = SpeedFeedback.from_time_constant(ship, 12.0, 40.0,
                                          thrust_limits=PropellerLimits(ship.propeller))
    closed = ship.simulate(fb, t, 4.0, reference=True)
    assert closed.ok
    assert np.all(closed.lower <= closed.reference) and np.all(closed.reference <= closed.upper)
    assert np.all(closed.width <= closed.band + 1e-9)  # within the a-priori band
    opened = ship.simulate(float(ship.thrust_for_speed(12.0)), t, 4.0, reference=True)
    # feedback adds K to the contraction rate, so the steady band is narrower
    assert closed.width[-1] < 0.5 * opened.width[-1]
    assert abs(closed.reference[-1] - 12.0) < closed.width[-1]


def test_feedback_with_propeller_limits_runs_compiled_and_its_bounds_hold(ship):
    # it ran as a Python callable, 37 times slower (6.2 against 0.17 s for 1,000
    # scenarios over 600 s); the limits move with the speed, so its margin is the
    # error estimate, not proved
    from fuzzyship import engine
    from fuzzyship.programme import Programme, as_drive

    limits = PropellerLimits(ship.propeller)
    reference = Programme([0.0, 300.0, 300.0, 600.0], [12.0, 12.0, 3.0, 3.0])
    fb = SpeedFeedback(ship, reference, 3e6, thrust_limits=limits)  # saturates both ways
    t = np.linspace(0.0, 600.0, 601)
    assert as_drive(ship, fb, None, t, 1).kind == engine.FORCE_FEEDBACK
    u0 = np.array([0.0, 4.0, 12.0, 16.5])
    res = ship.simulate(fb, t, u0)
    assert res.ok and not res.rigorous
    assert "SpeedFeedback with PropellerLimits: limits that move with the speed" in res.rigour
    m = ship.total_mass

    def law(s, y, mid):  # the reference on the side of its jump that the piece is on
        return float(fb(min(s, np.nextafter(300.0, 0.0)) if mid < 300.0 else s, y))

    top, bottom = [], []
    for i, start in enumerate(u0):
        # the nominal line under the same law, restarted at the reference's jump
        # (measured: 1.8e-7 m/s from it; 1.2e-6 as a Python callable). The law's
        # saturation kinks are left to the error control: a max_step of 0.5 s changed
        # the distance by 1e-9 m/s and took three times as long (the law costs 90 us
        # a call in Python)
        nominal = restarted_solution(
            lambda s, y, mid: float(ship.derivative(s, y, law(s, y, mid))), t, start, (300.0,),
            rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(res.nominal[i], nominal, rtol=0, atol=5e-7)
        exact = restarted_solution(
            lambda s, y, mid: (law(s, y, mid) - float(ship.curve(y))) / m, t, start, (300.0,),
            rtol=1e-11, atol=1e-12)
        assert np.all(res.lower[i] <= exact) and np.all(exact <= res.upper[i]), i
        thrust = fb(t, exact)
        low, high = limits(exact)
        top.append(np.any(thrust == high))
        bottom.append(np.any(thrust == low))
    assert any(top) and any(bottom)  # both limits bind somewhere


def test_propeller_limits_of_a_propeller_of_its_own_run_its_own_thrust(ship):
    # a hostile review: a Propeller subclass that derates its thrust was compiled as the
    # plain propeller, 1.9 m/s off the true ship with ok=True, and a duck-typed one
    # crashed on its missing kernel_params
    import dataclasses

    from scipy.integrate import solve_ivp

    import fuzzyship as fs

    @dataclasses.dataclass(frozen=True)
    class Derated(fs.Propeller):  # delivers 60 % of the open-water thrust
        def net_thrust(self, u, n):
            return 0.6 * super().net_thrust(u, n)

    class Duck:
        max_shaft_speed = ship.propeller.max_shaft_speed

        def net_thrust(self, u, n):
            return 0.6 * ship.propeller.net_thrust(u, n)

    m = ship.total_mass
    for prop in (Derated(**dataclasses.asdict(ship.propeller)), Duck()):
        law = SpeedFeedback(ship, 16.5, 1e7, thrust_limits=PropellerLimits(prop))
        res = ship.simulate(law, [0.0, 1500.0], 5.0)
        def rate(t, y, law=law):
            return [(float(law(t, y[0])) - float(ship.curve(y[0]))) / m]

        exact = solve_ivp(rate, (0.0, 1500.0), [5.0], method="DOP853", rtol=1e-11,
                          atol=1e-12).y[0, -1]
        assert res.lower[-1] <= exact <= res.upper[-1]
        assert res.upper[-1] < 15.0  # derated: the bounds know it cannot reach 16.5 m/s
        assert "Python callable" in res.rigour
    # and the model's own propeller of its own is not taken for the plain one either
    derated = dataclasses.replace(ship, propeller=Derated(**dataclasses.asdict(ship.propeller)))
    with pytest.raises(ParameterError, match=r"propeller is a Derated with a thrust of its "
                                             r"own, not a plain fuzzyship.Propeller.*"
                                             r"thrust=lambda t, u"):
        derated.simulate(shaft_speed=2.0, t=[0.0, 100.0], u0=5.0)
    with pytest.raises(ParameterError, match="not a plain fuzzyship.Propeller"):
        derated.step_shaft_speed(5.0, 2.0, 1.0)


def test_a_law_designed_on_another_model_keeps_its_own_feedforward(ship):
    # a hostile review: a controller designed on the clean hull and run on a fouled one
    # took the fouled model's R_nom as its feedforward when compiled, 0.52 m/s above
    # the true ship with rigorous=True
    from scipy.integrate import solve_ivp

    import fuzzyship as fs

    fouled = fs.SurgeModel(mass=ship.mass, added_mass=ship.added_mass,
                           curve=fs.PowerLaw(1.3 * 6632.8, 2.0), speed_range=ship.speed_range,
                           tolerance=ship.tolerance, regimes=ship.regimes)
    m = fouled.total_mass
    for reference in (10.0, Programme([0.0, 1000.0, 1000.0, 2000.0], [10.0, 10.0, 8.0, 8.0])):
        law = SpeedFeedback(ship, reference, 2e5)
        res = fouled.simulate(law, np.linspace(0.0, 2000.0, 201), 5.0)
        assert not res.rigorous and "designed on another model" in res.rigour
        exact = 5.0
        for a, b in ((0.0, 1000.0), (1000.0, 2000.0)):
            def rate(t, y, mid=0.5 * (a + b), law=law):
                return [(float(law(mid, y[0])) - float(fouled.curve(y[0]))) / m]

            exact = solve_ivp(rate, (a, b), [exact], method="DOP853", rtol=1e-11,
                              atol=1e-12).y[0, -1]
        assert res.lower[-1] <= exact <= res.upper[-1]
        assert exact < 9.5  # the law's own feedforward does not reach its reference here
    # a law on the very model it runs on stays compiled and proved
    assert ship.simulate(SpeedFeedback(ship, 10.0, 2e5), [0.0, 500.0], 5.0).rigorous


def test_a_propeller_with_a_thrust_of_its_own_per_instance_is_refused(ship):
    # a hostile review: an instance attribute net_thrust got the plain thrust
    import dataclasses

    from fuzzyship.propulsion import Propeller, engine_computes_its_thrust

    own = dataclasses.replace(ship.propeller)
    object.__setattr__(own, "net_thrust", lambda u, n: 0.5 * Propeller.net_thrust(own, u, n))
    assert not engine_computes_its_thrust(own)
    assert engine_computes_its_thrust(ship.propeller)
    with pytest.raises(ParameterError, match="with a thrust of its own"):
        dataclasses.replace(ship, propeller=own).simulate(shaft_speed=2.0, t=[0.0, 60.0],
                                                          u0=8.0)


def test_propeller_limits_that_cross_within_the_range_are_refused(ship):
    # K_T's even terms negative enough that full astern out-pushes full ahead within the
    # range: the law itself refuses such limits there, and so does the compiled drive;
    # beyond the range (a trial stage far out) the engine carries on (a hostile review:
    # a NaN there stopped a legitimate run, blaming the law at 0 m/s)
    import dataclasses

    from fuzzyship.programme import Programme
    from fuzzyship.uncertainty import Uncertainty

    steep = dataclasses.replace(ship.propeller, kt=(0.45, -0.25, -2.0))
    law = SpeedFeedback(ship, 8.0, 1e6, thrust_limits=PropellerLimits(steep))
    with pytest.raises(ParameterError, match=r"PropellerLimits: at u = .* m/s the propeller's "
                                             r"full astern thrust .* exceeds its full ahead"):
        ship.simulate(law, [0.0, 100.0], 0.0)
    # crossing at 17.5 m/s: past the range, but not past it shifted by a current the
    # law sees (a maintainer's review: given as uncertainty= it was not checked)
    near = dataclasses.replace(ship.propeller, kt=(0.45, -0.25, -0.67))
    low, high = PropellerLimits(near)(np.array([17.0, 18.0]))
    assert low[0] < high[0] and low[1] > high[1]
    edge = SpeedFeedback(ship, 8.0, 1e6, thrust_limits=PropellerLimits(near))
    assert ship.simulate(edge, [0.0, 100.0], 5.0).ok
    with pytest.raises(ParameterError, match=r"PropellerLimits: at u = 17\.(49|50)"):
        ship.simulate(edge, [0.0, 100.0], 5.0, uncertainty=Uncertainty(current=(-1.0, 1.0)))
    with pytest.raises(ParameterError, match=r"PropellerLimits: at u = 17\.(49|50)"):
        ship.simulate(edge, [0.0, 100.0], 5.0, current=1.0)
    # a known head current shifts what the law sees below the range's top: not refused
    # for the range itself (a hostile review)
    edge_ok = ship.simulate(edge, [0.0, 100.0], 5.0, current=-0.5)
    assert edge_ok.ok
    # a dip of K_T's even part between grid points (0.006 m/s wide at 10 m/s) is found
    p0 = ship.propeller
    per_speed = (1.0 - p0.wake_fraction) / (p0.max_shaft_speed * p0.diameter)
    j1, j2 = per_speed * 9.997, per_speed * 10.003
    k4 = 0.527 / (j1**2 * j2**2)
    dip = dataclasses.replace(p0, kt=(0.527, -0.455, -k4 * (j1**2 + j2**2), 0.0, k4))
    grid = np.linspace(0.0, 17.0, 2001)
    low, high = PropellerLimits(dip)(grid)
    assert np.all(low <= high)  # the grid alone does not see it
    dipped = SpeedFeedback(ship, 12.0, 1e7, thrust_limits=PropellerLimits(dip))
    with pytest.raises(ParameterError, match=r"PropellerLimits: at u = 10 m/s"):
        dataclasses.replace(ship, propeller=dip).simulate(dipped, [0.0, 60.0], 9.0)
    mild = dataclasses.replace(ship.propeller, kt=(0.45, -0.25, -0.2))  # crosses at 32 m/s
    ramp = SpeedFeedback(ship, Programme([0.0, 100.0, 100.0, 600.0], [0.0, 0.0, 8.0, 8.0]),
                         1e7, thrust_limits=PropellerLimits(mild))
    res = ship.simulate(ramp, [0.0, 600.0], 0.0)
    assert abs(res.nominal[-1] - 8.0) < 1e-6


# -- PDC by LMIs ---------------------------------------------------------------------


def test_pdc_gains_satisfy_the_lmis(ship):
    pytest.importorskip("cvxpy")
    alpha = 0.01
    design = pdc_gains(ship, decay_rate=alpha, initial_error=8.0)
    assert design.status in ("optimal", "optimal_inaccurate")
    P, F = design.lyapunov, design.gains
    assert np.all(np.linalg.eigvalsh(P) > 0)
    m = ship.total_mass
    B = np.array([[1.0 / m], [0.0]])
    scale = np.diag([1.0, 1.0 / 100.0])  # the LMIs' time unit, for a relative check
    for i, rule in enumerate(ship.rules):
        A = np.array([[-rule.slope / m, 0.0], [1.0, 0.0]])
        Acl = A - B @ F[i : i + 1]
        # decay: Acl' P + P Acl + 2 alpha P <= 0 (up to solver accuracy)
        G = Acl.T @ P + P @ Acl + 2 * alpha * P
        Gs = np.linalg.inv(scale) @ G @ np.linalg.inv(scale)
        Ps = np.linalg.inv(scale) @ P @ np.linalg.inv(scale)
        assert np.max(np.linalg.eigvalsh(Gs)) <= 1e-6 * np.max(np.linalg.eigvalsh(Ps))
        assert np.max(np.linalg.eigvals(Acl).real) < -alpha * 0.99
    # the controller is the same law as T = R_nom(r) - F(u) x
    np.testing.assert_array_equal(design.controller.proportional, F[:, 0])
    np.testing.assert_array_equal(design.controller.integral, F[:, 1])
    assert design.input_bound > 0
    # the design certifies the rate it was asked for, checked after the solve
    assert design.certified_decay_rate >= alpha


def test_pdc_refuses_gains_the_solvers_accuracy_does_not_certify(ship, monkeypatch):
    # an RL user's report: at decay_rate 0.3 the solver said "optimal" but its P and F
    # certified only 0.299988 1/s. The LMIs now ask for 0.1 % more and the result is
    # checked; asking for less than requested (as a solver's tolerance may) is refused
    pytest.importorskip("cvxpy")
    from fuzzyship import controllers

    monkeypatch.setattr(controllers, "_PDC_RATE_MARGIN", -0.01)
    with pytest.raises(ParameterError, match=r"certify only 0\.29\d* 1/s"):
        pdc_gains(ship, decay_rate=0.3, initial_error=1.0)


def test_pdc_infeasible_decay_rate(ship):
    pytest.importorskip("cvxpy")
    with pytest.raises(ParameterError, match="PDC LMIs are .* lower the decay rate"):
        pdc_gains(ship, decay_rate=1e3, initial_error=1.0)


def test_pdc_without_cvxpy(ship, monkeypatch):
    monkeypatch.setitem(sys.modules, "cvxpy", None)
    with pytest.raises(ImportError, match=r"pip install \"fuzzyship\[lmi\]\""):
        pdc_gains(ship, decay_rate=0.01, initial_error=1.0)


@pytest.mark.parametrize("u0", [3.0, np.array([3.0, 4.0])])
def test_callable_limits_with_low_above_high_are_refused(u0):
    # a hostile review: np.clip of low > high quietly applied the upper limit
    import warnings

    from fuzzyship.config import load_model
    from fuzzyship.controllers import SpeedFeedback

    ship = load_model(Path(__file__).resolve().parents[1] / "configs" / "container_ship.yaml")
    law = SpeedFeedback(ship, 5.0, 1e5, lambda u: (1e6, 0.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # and no "fails on arrays" detour on the way
        with pytest.raises(ParameterError, match=r"thrust_limits\(3.0 m/s\) gave low = "
                           r"1000000.0 N above high = 0.0 N"):
            ship.simulate(law, np.linspace(0.0, 100.0, 11), u0)


def test_pi_gains_refuses_a_sampled_model():
    # a control engineer's review: local_models(dt=...) then pi_gains gave a k_p 11.7
    # times too large, without a word
    import fuzzyship as fs
    from fuzzyship.controllers import pi_gains

    ship = fs.load_model(Path(__file__).parents[1] / "configs" / "container_ship.yaml")
    continuous = pi_gains(ship.jacobian(10.0), 0.05)
    with pytest.raises(ParameterError, match=r"local_model is sampled \(dt = 1.0 s\); "
                                             r"pi_gains places the poles of the continuous"):
        pi_gains(ship.jacobian(10.0, dt=1.0), 0.05)
    assert pi_gains(ship.local_models()[3], 0.05) != continuous  # another rule, no error


def test_pi_gains_names_a_to_statesp_tuple():
    import fuzzyship as fs
    from fuzzyship.controllers import pi_gains

    pytest.importorskip("control")
    from fuzzyship.control import to_statesp

    ship = fs.load_model(Path(__file__).parents[1] / "configs" / "container_ship.yaml")
    with pytest.raises(ParameterError, match=r"to_statesp returns \(system, operating "
                                             r"point\): give the system"):
        pi_gains(to_statesp(ship, 10.0), 0.05)
    assert pi_gains(to_statesp(ship, 10.0)[0], 0.05) == pi_gains(ship.jacobian(10.0), 0.05)
