"""The python-control adapter: nlsys and ss plants agree with the model itself."""

from __future__ import annotations

import dataclasses
import sys
import types
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fuzzyship import blend
from fuzzyship import control as fc
from fuzzyship.config import load_model
from fuzzyship.controllers import ScheduledPI
from fuzzyship.errors import DomainError, ParameterError
from fuzzyship.propulsion import rpm_to_rev_per_s

try:
    import control as ct
except ImportError:  # the tests of the missing-extra message still run
    ct = None

needs_control = pytest.mark.skipif(ct is None, reason="python-control is not installed")

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "container_ship.yaml"

# Tight solver settings for input_output_response, so that the comparison measures
# the adapter and not python-control's default rtol = 1e-3.
TIGHT = {"rtol": 1e-10, "atol": 1e-12}
SPEED_ATOL = 1e-6  # [m/s] agreement of two integrations of the same ODE


@pytest.fixture(scope="module")
def ship():
    """Son & Nomoto container ship with its propeller (configs/container_ship.yaml)."""
    return load_model(CONFIG)


@pytest.fixture(scope="module")
def bare_ship(ship):
    """The same hull without a propeller."""
    return dataclasses.replace(ship, propeller=None)


def _respond(system, t, inputs, x0):
    return ct.input_output_response(
        system, t, inputs, initial_state=x0, solve_ivp_kwargs=TIGHT
    )


# -- names ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("which", "states"),
    [
        ("nominal", ["u"]),
        ("exact", ["u"]),
        ("bounds", ["u_nominal", "u_lower", "u_upper"]),
    ],
)
@pytest.mark.parametrize("signal", ["thrust", "shaft_speed"])
@needs_control
def test_nlsys_signal_names(ship, which, states, signal):
    system = fc.to_nlsys(ship, which=which, input=signal, name="plant")
    assert isinstance(system, ct.NonlinearIOSystem)
    assert system.name == "plant"
    assert system.input_labels == [signal]
    assert system.state_labels == states
    assert system.output_labels == states
    assert system.isctime()


@needs_control
def test_statesp_and_local_names(ship):
    system, _ = fc.to_statesp(ship, 10.0, name="lin")
    assert (system.name, system.input_labels, system.state_labels, system.output_labels) == (
        "lin", ["thrust"], ["u"], ["u"]
    )
    shaft_system, _ = fc.to_statesp(ship, 10.0, input="shaft_speed")
    assert shaft_system.input_labels == ["shaft_speed"]
    local = fc.local_statesp(ship)
    assert [s.name for s in local] == [f"{r.regime}[{r.index}]" for r in ship.rules]
    assert fc.local_statesp(ship, affine=True)[0].input_labels == ["thrust", "offset"]


# -- nlsys against model.simulate --------------------------------------------------------


def test_vectorised_blend_matches_each_line(ship):
    # to_nlsys(which='bounds') evaluates three line families in one blend.evaluate call
    u = np.array([0.3, 6.2, 16.9])
    lines = np.arange(3)  # the states' lines: state k follows blend line k
    together = blend.evaluate(ship.table, u, lines)
    for k, line in enumerate(lines):
        alone = float(blend.evaluate(ship.table, u[k:k + 1], int(line))[0])
        assert together[k] == pytest.approx(alone, rel=1e-15)
    assert fc._BOUND_STATES == ("u_nominal", "u_lower", "u_upper")
    assert [f"u_{name}" for name in blend.TRAJECTORIES] == list(fc._BOUND_STATES)


@pytest.mark.parametrize(
    ("thrust", "u0"),
    [
        (1.2e6, 2.0),  # acceleration through both regimes
        (0.0, 12.5),  # coasting stop
    ],
)
@needs_control
def test_nominal_nlsys_matches_simulate(ship, thrust, u0):
    t = np.linspace(0.0, 1500.0, 301)
    ref = ship.simulate(thrust, t, u0)
    resp = _respond(fc.to_nlsys(ship), t, thrust, [u0])
    np.testing.assert_allclose(resp.outputs, ref.nominal, rtol=0, atol=SPEED_ATOL,
                               err_msg="nlsys nominal vs simulate nominal [m/s]")


@needs_control
def test_bounds_nlsys_matches_simulate(ship):
    t = np.linspace(0.0, 1500.0, 301)
    # a sampled programme: both join the samples linearly in time
    thrust = np.interp(t, [0.0, 300.0, 600.0, 1500.0], [5e5, 1.6e6, 1.6e6, 2e5])
    ref = ship.simulate(thrust, t, 3.0)
    assert ref.ok
    resp = _respond(fc.to_nlsys(ship, which="bounds"), t, thrust, [3.0] * 3)
    nominal, lower, upper = resp.outputs
    margin = ref.numerical_margin
    np.testing.assert_allclose(nominal, ref.nominal, rtol=0, atol=SPEED_ATOL,
                               err_msg="u_nominal [m/s]")
    # simulate widens its bounds outward by its integration-error estimate
    np.testing.assert_allclose(lower, ref.lower + margin, rtol=0, atol=SPEED_ATOL,
                               err_msg="u_lower [m/s]")
    np.testing.assert_allclose(upper, ref.upper - margin, rtol=0, atol=SPEED_ATOL,
                               err_msg="u_upper [m/s]")
    assert np.all(lower <= nominal) and np.all(nominal <= upper)


@needs_control
def test_bounds_nlsys_at_the_documented_tolerance_enclose_the_exact_speed(ship):
    # to_nlsys's docstring: at python-control's default rtol 1e-3 the exact speed left
    # the bounds by 2.7e-4 m/s from 2 m/s at 400 kN; the tolerance it gives holds
    t = np.linspace(0.0, 1500.0, 301)
    exact = solve_ivp(lambda s, y: [(4e5 - float(ship.curve(y[0]))) / ship.total_mass],
                      (0.0, 1500.0), [2.0], t_eval=t, rtol=1e-11, atol=1e-12,
                      method="DOP853").y[0]
    resp = ct.input_output_response(fc.to_nlsys(ship, which="bounds"), t,
                                    np.full_like(t, 4e5), initial_state=[2.0] * 3,
                                    solve_ivp_kwargs=dict(rtol=1e-9, atol=1e-10))
    _, lower, upper = resp.outputs
    assert np.all(lower <= exact) and np.all(exact <= upper), (
        float(np.max(lower - exact)), float(np.max(exact - upper)))


@needs_control
def test_shaft_speed_bounds_nlsys_matches_simulate(ship):
    t = np.linspace(0.0, 1500.0, 301)
    # to just below the propeller's 160 rpm: python-control's interpolation of the input
    # between samples may round a hair above it
    n = np.interp(t, [0.0, 100.0, 160.0, 1500.0], rpm_to_rev_per_s([70.0, 70.0, 159.0, 159.0]))
    ref = ship.simulate(t=t, u0=7.3, shaft_speed=n)
    resp = _respond(fc.to_nlsys(ship, which="bounds", input="shaft_speed"), t, n, [7.3] * 3)
    margin = ref.numerical_margin
    np.testing.assert_allclose(resp.outputs[0], ref.nominal, rtol=0, atol=SPEED_ATOL)
    np.testing.assert_allclose(resp.outputs[1], ref.lower + margin, rtol=0, atol=SPEED_ATOL)
    np.testing.assert_allclose(resp.outputs[2], ref.upper - margin, rtol=0, atol=SPEED_ATOL)


@needs_control
def test_exact_nlsys_matches_reference(ship):
    t = np.linspace(0.0, 1500.0, 151)
    ref = ship.simulate(1.2e6, t, 2.0, reference=True)
    resp = _respond(fc.to_nlsys(ship, which="exact"), t, 1.2e6, [2.0])
    np.testing.assert_allclose(resp.outputs, ref.reference, rtol=0, atol=SPEED_ATOL,
                               err_msg="exact nlsys vs solve_ivp reference [m/s]")


@needs_control
def test_nlsys_is_side_effect_free(ship):
    system = fc.to_nlsys(ship, which="bounds")
    t = np.linspace(0.0, 200.0, 21)
    first = _respond(system, t, 1e6, [5.0] * 3).outputs
    second = _respond(system, t, 1e6, [5.0] * 3).outputs
    np.testing.assert_array_equal(first, second)


# -- linearization -------------------------------------------------------------------


@pytest.mark.parametrize("u0", [0.5, 6.5, 12.0, 16.5])
@needs_control
def test_statesp_matches_finite_differences(ship, u0):
    system, op = fc.to_statesp(ship, u0)
    assert op.speed == u0
    assert op.thrust == pytest.approx(float(ship.thrust_for_speed(u0)), rel=1e-15)
    # the operating point is an equilibrium of the nominal model
    assert abs(ship.derivative(0.0, u0, op.thrust)) < 1e-15
    h = 1e-5
    dfdu = (ship.derivative(0.0, u0 + h, op.thrust)
            - ship.derivative(0.0, u0 - h, op.thrust)) / (2 * h)
    np.testing.assert_allclose(system.A, [[dfdu]], rtol=1e-6, err_msg="A [1/s]")
    np.testing.assert_allclose(system.B, [[1.0 / ship.total_mass]], rtol=1e-15)
    np.testing.assert_array_equal(system.C, [[1.0]])
    np.testing.assert_array_equal(system.D, [[0.0]])


@needs_control
def test_statesp_round_trip_with_control_linearize(ship):
    # python-control's own numerical linearization of the nlsys gives it back
    u0 = 9.0
    system, op = fc.to_statesp(ship, u0)
    numeric = ct.linearize(fc.to_nlsys(ship), [u0], [op.thrust], eps=1e-4)
    # python-control uses forward differences: an O(eps) error in A
    np.testing.assert_allclose(numeric.A, system.A, rtol=1e-4)
    np.testing.assert_allclose(numeric.B, system.B, rtol=1e-6)


@needs_control
def test_shaft_speed_statesp_matches_finite_differences(ship):
    u0 = 12.0
    system, op = fc.to_statesp(ship, u0, input="shaft_speed")
    prop, m = ship.propeller, ship.total_mass

    def f(u, n):  # du/dt of the nominal model driven by the shaft speed n [rev/s]
        return (float(prop.net_thrust(u, n)) - float(ship.thrust_for_speed(u))) / m

    n0 = op.shaft_speed
    assert abs(f(u0, n0)) < 1e-12
    h_u, h_n = 1e-5, 1e-4 / 60
    dfdu = (f(u0 + h_u, n0) - f(u0 - h_u, n0)) / (2 * h_u)
    dfdn = (f(u0, n0 + h_n) - f(u0, n0 - h_n)) / (2 * h_n)
    np.testing.assert_allclose(system.A, [[dfdu]], rtol=1e-6, err_msg="A [1/s]")
    np.testing.assert_allclose(system.B, [[dfdn]], rtol=1e-6, err_msg="B [m/s^2 per rev/s]")
    numeric = ct.linearize(fc.to_nlsys(ship, input="shaft_speed"), [u0], [n0], eps=1e-4 / 60)
    np.testing.assert_allclose(numeric.A, system.A, rtol=1e-4)  # forward differences
    np.testing.assert_allclose(numeric.B, system.B, rtol=1e-4)


@needs_control
def test_operating_point_without_propeller(bare_ship):
    _, op = fc.to_statesp(bare_ship, 10.0)
    assert op.shaft_speed is None


@needs_control
def test_local_statesp_matches_local_models(ship):
    systems = fc.local_statesp(ship)
    assert len(systems) == len(ship.rules)
    for system, local in zip(systems, ship.local_models(), strict=True):
        np.testing.assert_array_equal(system.A, local.A)
        np.testing.assert_array_equal(system.B, local.B)


@needs_control
def test_local_statesp_affine_is_the_rule_midline(ship):
    # fed offset = 1, rule k's system is m du/dt = T - (a u + c) exactly
    k = 20
    rule = ship.rules[k]
    system = fc.local_statesp(ship, affine=True)[k]
    m, a, c = ship.total_mass, rule.slope, rule.nominal_intercept
    thrust, u0 = 1.0e6, 9.0
    t = np.linspace(0.0, 600.0, 61)
    resp = _respond(system, t, [np.full_like(t, thrust), np.ones_like(t)], [u0])
    u_inf = (thrust - c) / a
    exact = u_inf + (u0 - u_inf) * np.exp(-a * t / m)
    np.testing.assert_allclose(np.ravel(resp.outputs), exact, rtol=0, atol=SPEED_ATOL)


# -- controller wrapper -----------------------------------------------------------------


@needs_control
def test_controller_nlsys_closes_the_loop(ship):
    pi = ScheduledPI.from_poles(ship, 0.02, 1.0)
    controller = fc.controller_nlsys(pi, name="pi")
    assert controller.input_labels == ["u_ref", "u"]
    assert controller.state_labels == ["z"]
    assert controller.output_labels == ["thrust"]
    loop = ct.interconnect([fc.to_nlsys(ship, name="ship"), controller],
                           inputs=["u_ref"], outputs=["u", "thrust"])
    t = np.linspace(0.0, 1200.0, 121)
    resp = ct.input_output_response(loop, t, 10.0, initial_state=[8.0, 0.0])
    assert resp.outputs[0, -1] == pytest.approx(10.0, abs=1e-3)
    assert resp.outputs[1, -1] == pytest.approx(float(ship.thrust_for_speed(10.0)), rel=1e-3)


def test_controller_nlsys_refuses_other_objects():
    with pytest.raises(ParameterError, match="must be a fuzzyship.controllers.ScheduledPI"):
        fc.controller_nlsys(object())


# -- errors --------------------------------------------------------------------------


def test_unknown_which_and_input(ship):
    with pytest.raises(ParameterError, match="which must be 'nominal', 'bounds' or 'exact', "
                                             "got 'upper'"):
        fc.to_nlsys(ship, which="upper")
    with pytest.raises(ParameterError,
                       match="input must be 'thrust' or 'shaft_speed', got 'force'"):
        fc.to_nlsys(ship, input="force")
    with pytest.raises(ParameterError, match="input must be 'thrust' or 'shaft_speed'"):
        fc.to_statesp(ship, 5.0, input="force")


def test_shaft_speed_needs_a_propeller(bare_ship):
    with pytest.raises(ParameterError,
                       match="has no propeller, so it cannot take input='shaft_speed'"):
        fc.to_nlsys(bare_ship, input="shaft_speed")
    with pytest.raises(ParameterError, match="has no propeller"):
        fc.to_statesp(bare_ship, 5.0, input="shaft_speed")


@needs_control
def test_statesp_refuses_a_propeller_with_a_thrust_of_its_own(ship):
    # a hostile review: the operating point was the plain propeller's closed form, off
    # the equilibrium of to_nlsys, which runs the propeller's own net_thrust
    import dataclasses

    import fuzzyship as fs

    @dataclasses.dataclass(frozen=True)
    class Derated(fs.Propeller):
        def net_thrust(self, u, n):
            return 0.8 * super().net_thrust(u, n)

    derated = dataclasses.replace(ship, propeller=Derated(**dataclasses.asdict(ship.propeller)))
    with pytest.raises(ParameterError, match="thrust of its own.*the linearization"):
        fc.to_statesp(derated, 8.0, input="shaft_speed")
    _, op = fc.to_statesp(derated, 8.0)  # in thrust: its shaft speed is not guessed
    assert op.shaft_speed is None


@needs_control
def test_statesp_outside_range(ship):
    with pytest.raises(DomainError, match="outside the model's speed_range"):
        fc.to_statesp(ship, 18.0)
    with pytest.raises(ParameterError, match="u0 must be finite"):
        fc.to_statesp(ship, float("nan"))


@pytest.mark.parametrize(
    "call",
    [
        lambda m: fc.to_nlsys(m),
        lambda m: fc.to_statesp(m, 5.0),
        lambda m: fc.local_statesp(m),
        lambda m: fc.controller_nlsys(ScheduledPI.from_poles(m, 0.02)),
    ],
    ids=["to_nlsys", "to_statesp", "local_statesp", "controller_nlsys"],
)
def test_missing_extra_says_how_to_install(ship, monkeypatch, call):
    monkeypatch.setitem(sys.modules, "control", None)  # makes `import control` fail
    with pytest.raises(ImportError, match=r"pip install \"fuzzyship\[control\]\" \(from a "
                                          r"clone of the repository: pip install "
                                          r"\"\.\[control\]\"\)"):
        call(ship)


def test_too_old_control_says_how_to_upgrade(ship, monkeypatch):
    old = types.ModuleType("control")
    old.__version__ = "0.9.4"  # before nlsys
    monkeypatch.setitem(sys.modules, "control", old)
    with pytest.raises(ImportError,
                       match=r"found 0\.9\.4.*pip install -U \"fuzzyship\[control\]\""):
        fc.to_nlsys(ship)


@needs_control
@pytest.mark.parametrize("which", ["nominal", "bounds", "exact"])
def test_disturbance_and_current_inputs(ship, which):
    from scipy.integrate import solve_ivp

    t = np.linspace(0.0, 400.0, 81)
    thrust, d, c = 9e5, -1.5e5, 0.4
    system = fc.to_nlsys(ship, which=which, disturbance=True)
    assert system.input_labels == ["thrust", "disturbance", "current"]
    n = system.nstates
    resp = _respond(system, t, np.array([[thrust], [d], [c]]) * np.ones(t.size), [6.0] * n)
    m = ship.total_mass
    lines = {"nominal": [blend.NOMINAL], "bounds": [blend.NOMINAL, blend.LOWER, blend.UPPER]}

    def rhs(_, x):
        water = x - c  # R acts on the speed through the water
        if which == "exact":
            return (thrust + d - ship.curve(water)) / m
        return (thrust + d - blend.evaluate(ship.table, water, lines[which])) / m

    ref = solve_ivp(rhs, (0.0, 400.0), [6.0] * n, t_eval=t, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(np.atleast_2d(resp.outputs), ref.y, rtol=0, atol=SPEED_ATOL)
    # without the flag, the same system as before
    assert fc.to_nlsys(ship, which=which).input_labels == ["thrust"]


def test_thrust_statesp_holds_beyond_the_propellers_top_speed(ship):
    # a hostile review: above the 160 rpm steady speed (about 16.75 m/s) the thrust-input
    # linearization raised, since it worked out a shaft speed it does not need
    system, point = fc.to_statesp(ship, 16.9)
    assert point.shaft_speed is None and point.speed == 16.9
    np.testing.assert_allclose(system.A, ship.jacobian(16.9).A, rtol=0, atol=0)
    with pytest.raises(DomainError, match="max_shaft_speed|max_rpm|beyond"):
        fc.to_statesp(ship, 16.9, input="shaft_speed")


def test_range_exits_finds_where_a_response_left_the_range(ship):
    # a hostile review: driven past 17 m/s, the exported plant ran on to 21.9 m/s along
    # the blend's extension without a word, where simulate holds and reports the exit.
    # The plant cannot tell a trial stage from the solution; range_exits checks the
    # solution, and finds the exit simulate finds
    import control as ct

    t = np.linspace(0.0, 600.0, 601)
    for which, names in (("nominal", ["nominal"]), ("bounds", ["nominal", "lower", "upper"])):
        resp = _respond(fc.to_nlsys(ship, which=which), t, np.full_like(t, 3e6),
                        [16.0] * len(names))
        exits = fc.range_exits(ship, resp)
        assert [e.trajectory for e in exits] == names
        assert all(e.speed == 17.0 for e in exits)
    # the true ship's plant names its exit so, not "nominal" (a maintainer's review)
    resp = _respond(fc.to_nlsys(ship, which="exact"), t, np.full_like(t, 3e6), [16.0])
    assert [e.trajectory for e in fc.range_exits(ship, resp, which="exact")] == ["exact"]
    with pytest.raises(ParameterError, match="which"):
        fc.range_exits(ship, resp, which="true")
    res = quiet_simulate(ship, 3e6, t, 16.0)
    (nominal,) = [e for e in res.exits if e.trajectory == "nominal"]
    assert abs(exits[0].time - nominal.time) < 0.05  # outputs 1 s apart, interpolated
    # held just below the top of the range: none, with python-control's default tolerances
    hold = float(ship.thrust_for_speed(16.99))
    resp = ct.input_output_response(fc.to_nlsys(ship), t, np.full_like(t, hold), X0=[16.0])
    assert fc.range_exits(ship, resp) == ()
    # under a current, the speed through the water is what must stay in the range: a
    # head current of 2 m/s from t = 300 s takes 15.5 m/s past 17 through the water
    plant = fc.to_nlsys(ship, disturbance=True)
    current = np.where(t < 300.0, 0.0, -2.0)
    inputs = np.vstack([np.full_like(t, float(ship.thrust_for_speed(15.5))),
                        np.zeros_like(t), current])
    resp = _respond(plant, t, inputs, [15.5])
    (exit_,) = fc.range_exits(ship, resp)
    assert exit_.trajectory == "nominal" and exit_.speed == 17.0
    assert 299.0 <= exit_.time <= 300.0


def quiet_simulate(model, thrust, t, u0):
    import warnings

    from fuzzyship.errors import DomainWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DomainWarning)
        return model.simulate(thrust, t, u0)


def test_range_exits_inside_an_interconnection(ship):
    # a hostile review: in an interconnection python-control prefixes the states with
    # the plant's name, and range_exits skipped them all, answering "stayed in range"
    import control as ct

    t = np.linspace(0.0, 60.0, 121)
    law = ct.nlsys(None, lambda t, x, u, p: np.array([5e6 * (u[0] - u[1])]),
                   inputs=["u_ref", "u"], outputs=["thrust"], name="ctrl")
    loop = ct.interconnect([fc.to_nlsys(ship, name="ship"), law], inputs=["u_ref"],
                           outputs=["u"])
    resp = ct.input_output_response(loop, t, np.full_like(t, 20.0), X0=[15.0])
    with pytest.raises(ParameterError, match=r"no state of a to_nlsys plant.*'ship_u'"):
        fc.range_exits(ship, resp)
    (exit_,) = fc.range_exits(ship, resp, plant="ship")
    assert exit_.speed == 17.0 and 0.0 < exit_.time < 60.0
    # a bounds plant's prefixed states are found without a name
    bounds = fc.to_nlsys(ship, which="bounds", name="plant")
    law = ct.nlsys(None, lambda t, x, u, p: np.array([5e6 * (u[0] - u[1])]),
                   inputs=["u_ref", "u_nominal"], outputs=["thrust"], name="ctrl")
    loop = ct.interconnect([bounds, law], inputs=["u_ref"],
                           outputs=["u_nominal", "u_lower", "u_upper"])
    resp = ct.input_output_response(loop, t, np.full_like(t, 20.0), X0=[15.0] * 3)
    assert [e.trajectory for e in fc.range_exits(ship, resp)] == ["nominal", "lower", "upper"]


def test_range_exits_takes_a_current_from_inside_an_interconnection(ship):
    # a last review: a current fed to the plant by another subsystem is no input of the
    # response, and the ground speed was checked instead; it is given as current=
    import control as ct

    t = np.linspace(0.0, 60.0, 121)
    law = ct.nlsys(None, lambda t, x, u, p: np.array([5e6 * (u[0] - u[1])]),
                   inputs=["u_ref", "u"], outputs=["thrust"], name="ctrl")
    sea = ct.nlsys(None, lambda t, x, u, p: np.array([-4.0]), inputs=[], outputs=["current"],
                   name="sea")
    loop = ct.interconnect([fc.to_nlsys(ship, name="ship", disturbance=True), law, sea],
                           inputs=["u_ref", "disturbance"], outputs=["u"])
    resp = ct.input_output_response(loop, t, np.vstack([np.full_like(t, 14.0), 0.0 * t]),
                                    X0=[14.0])
    assert 13.0 < resp.states[0, -1] < 14.0  # in the range over the ground: 17.6 in the water
    assert fc.range_exits(ship, resp, plant="ship", current=-4.0)[0].speed == 17.0
    # a standalone plant's response, with its name given all the same
    alone = _respond(fc.to_nlsys(ship, name="ship"), t, np.full_like(t, 3e6), [16.0])
    assert fc.range_exits(ship, alone, plant="ship")[0].speed == 17.0


@needs_control
@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")  # its inf*0
def test_a_config_path_is_a_plant_and_a_nan_input_is_refused(ship):
    # a control engineer's review: to_nlsys(path) failed on 'str' has no 'total_mass'
    # (the envs took a path), and a NaN thrust gave NaN rates, on which
    # input_output_response hung for minutes
    for which in ("nominal", "bounds"):
        from_path = fc.to_nlsys(CONFIG, which=which)
        assert from_path.state_labels == fc.to_nlsys(ship, which=which).state_labels
    a_path, a_model = fc.to_statesp(CONFIG, 8.0)[0], fc.to_statesp(ship, 8.0)[0]
    assert np.array_equal(a_path.A, a_model.A)
    with pytest.raises(ParameterError, match=r"model must be a fuzzyship.SurgeModel or the "
                                             r"path of a YAML config, got 3"):
        fc.to_nlsys(3)
    t = np.linspace(0.0, 10.0, 11)
    for inputs, name in ((np.full(11, np.nan), "thrust"),
                         (np.vstack([np.full(11, 1e6), np.full(11, np.inf), np.zeros(11)]),
                          "disturbance")):
        plant = fc.to_nlsys(ship, disturbance=name != "thrust")
        with pytest.raises(ParameterError, match=rf"input '{name}' must be finite, got "
                                                 r"(nan|inf) at t = 0\.0 s"):
            _respond(plant, t, inputs, [5.0])
