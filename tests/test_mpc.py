"""fuzzyship.mpc: the CasADi functions agree with the model they are built from."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

import fuzzyship as fs
from fuzzyship import blend
from fuzzyship.errors import ParameterError
from fuzzyship.mpc import casadi_resistance, to_casadi

ca = pytest.importorskip("casadi")

LINES = ("nominal", "lower_bound", "upper_bound")

# one probe regime of every shape on [0, 12] m/s, beside a regime covering the range
PROBES = {
    "trimf": (2.0, 6.0, 10.0), "trapmf": (2.0, 4.0, 8.0, 10.0),
    "pimf": (2.0, 4.0, 8.0, 10.0), "smf": (2.0, 8.0), "zmf": (2.0, 8.0),
    "gaussmf": (6.0, 2.0), "gauss2mf": (4.0, 1.0, 8.0, 2.0), "gbellmf": (3.0, 2.0, 6.0),
    "sigmf": (6.0, 0.8), "dsigmf": (3.0, 1.5, 8.0, 1.5), "psigmf": (3.0, 1.5, 8.0, -1.5),
}

CURVES = {
    "power": fs.PowerLaw(900.0, 2.3),
    "polynomial": fs.PolynomialResistance([0.0, 150.0, 40.0, 2.0]),
    "table": fs.TabulatedResistance([0.0, 3.0, 6.0, 9.0, 12.0],
                                    [0.0, 2.0e3, 9.0e3, 2.6e4, 6.5e4]),
    "callable": fs.CallableResistance(lambda u: 500.0 * u * np.abs(u) + 80.0 * u,
                                      domain=(0.0, 12.0)),
}


def probe_model(shape, curve):
    return fs.SurgeModel(
        mass=2.0e4, added_mass=1.0e3, curve=curve, speed_range=(0.0, 12.0), tolerance=0.5,
        regimes=[fs.Regime("probe", fs.Membership(shape, PROBES[shape])),
                 fs.Regime("cover", fs.Membership("trapmf", (0.0, 0.0, 12.0, 12.0)))])


def speeds(model, n=400, seed=0):
    lo, hi = model.speed_range
    rng = np.random.default_rng(seed)
    return np.concatenate([rng.uniform(lo, hi, n), [lo, hi], np.array(model.table.kinks)])


@pytest.mark.parametrize("curve", sorted(CURVES))
@pytest.mark.parametrize("shape", sorted(PROBES))
def test_rhs_agrees_with_the_model_for_every_shape_and_curve(shape, curve):
    model = probe_model(shape, CURVES[curve])
    u = speeds(model)
    thrust = np.random.default_rng(1).uniform(-5e3, 8e4, u.size)
    for line in LINES:
        f = to_casadi(model, line)
        got = np.array(f(u, thrust)).ravel()
        assert_allclose(got, model.derivative(0.0, u, thrust, line), rtol=0, atol=1e-12)


@pytest.mark.parametrize("shape", sorted(PROBES))
def test_jacobian_is_the_analytic_one(shape):
    model = probe_model(shape, CURVES["power"])
    # away from nodes and corners, where the one-sided slopes differ
    u = speeds(model, n=200, seed=2)[:200]
    kinks = np.asarray(model.table.kinks)
    u = u[np.min(np.abs(u[:, None] - kinks[None, :]), axis=1) > 1e-6]
    x, thrust = ca.SX.sym("u"), ca.SX.sym("thrust")
    for line in LINES:
        f = to_casadi(model, line)
        jac = ca.Function("j", [x, thrust], [ca.jacobian(f(x, thrust), ca.vertcat(x, thrust))])
        got = np.vstack([np.array(jac(v, 1e4)).ravel() for v in u])
        m = model.total_mass
        assert_allclose(got[:, 0], -model.resistance_derivative(u, line) / m,
                        rtol=1e-9, atol=1e-13)
        assert_allclose(got[:, 1], 1.0 / m, rtol=1e-15)


def test_container_ship_in_mx_and_outside_the_range(ship):
    u = np.concatenate([speeds(ship), [-0.5, 17.5, 20.0]])
    f_sx = to_casadi(ship, "nominal")
    f_mx = to_casadi(ship, "nominal", symbol="MX")
    ref = (2e5 - blend.evaluate(ship.table, u, blend.NOMINAL)) / ship.total_mass
    assert_allclose(np.array(f_sx(u, 2e5)).ravel(), ref, rtol=0, atol=1e-12)
    assert_allclose(np.array(f_mx(u, 2e5)).ravel(), ref, rtol=0, atol=1e-12)


def test_resistance_function_is_the_blend(ship):
    u = speeds(ship)
    for line, index in zip(LINES, (blend.NOMINAL, blend.LOWER, blend.UPPER), strict=True):
        r = casadi_resistance(ship, line)
        assert_allclose(np.array(r(u)).ravel(), blend.evaluate(ship.table, u, index),
                        rtol=1e-14, atol=1e-9)
    lower, upper = ship.resistance_bounds(u)
    fast = np.array(casadi_resistance(ship, "upper_bound")(u)).ravel()  # lower resistance
    slow = np.array(casadi_resistance(ship, "lower_bound")(u)).ravel()  # upper resistance
    assert np.all(fast <= ship.curve(u) + 1e-9)
    assert_allclose(slow, upper, rtol=1e-14)
    assert_allclose(fast, lower, rtol=1e-14)


def test_shaft_speed_input_uses_the_propeller(ship):
    prop = ship.propeller
    u = speeds(ship, n=100)
    n = np.random.default_rng(3).uniform(-0.9, 0.9, u.size) * prop.max_shaft_speed  # [rev/s]
    f = to_casadi(ship, "lower_bound", input="shaft_speed")
    net = prop.net_thrust(u, n)
    ref = (net - blend.evaluate(ship.table, u, blend.LOWER)) / ship.total_mass
    assert_allclose(np.array(f(u, n)).ravel(), ref, rtol=1e-12, atol=1e-12)
    assert f.name_in() == ["u", "shaft_speed"]
    # a propeller with a thrust of its own is not written as the plain one's expression
    # (a hostile review: 1,846,451 N against its own 1,477,160 N)
    import dataclasses

    import fuzzyship as fs

    @dataclasses.dataclass(frozen=True)
    class Derated(fs.Propeller):
        def net_thrust(self, u, n):
            return 0.8 * super().net_thrust(u, n)

    derated = dataclasses.replace(ship, propeller=Derated(**dataclasses.asdict(prop)))
    with pytest.raises(ParameterError, match="thrust of its own.*the CasADi expression"):
        to_casadi(derated, "lower_bound", input="shaft_speed")
    to_casadi(derated, "lower_bound", input="thrust")  # its propeller plays no part


def test_disturbance_and_current_inputs(boat):
    u = np.linspace(-1.0, 8.0, 50)
    d, c = 150.0, 0.7
    f = to_casadi(boat, "nominal", disturbance=True)
    assert f.name_in() == ["u", "thrust", "disturbance", "current"]
    ref = (900.0 + d - blend.evaluate(boat.table, u - c, blend.NOMINAL)) / boat.total_mass
    assert_allclose(np.array(f(u, 900.0, d, c)).ravel(), ref, rtol=0, atol=1e-12)
    # zero disturbance and current give the plain function
    plain = to_casadi(boat, "nominal")
    assert_allclose(np.array(f(u, 900.0, 0.0, 0.0)).ravel(), np.array(plain(u, 900.0)).ravel(),
                    rtol=0, atol=0)


def test_embeds_in_an_integrator_that_matches_the_engine(ship):
    # CasADi's own CVODES on the blend agrees with model.step, the engine's answer
    x, thrust = ca.SX.sym("u"), ca.SX.sym("thrust")
    f = to_casadi(ship, "nominal")
    sim = ca.integrator("sim", "cvodes", {"x": x, "p": thrust, "ode": f(x, thrust)}, 0.0, 60.0,
                        {"abstol": 1e-12, "reltol": 1e-12})
    end = float(sim(x0=4.0, p=6e5)["xf"])
    assert end == pytest.approx(ship.step(4.0, 6e5, 60.0), abs=1e-7)


def test_the_range_ends_keep_the_slope_and_a_nan_speed_stays_nan(ship):
    # a control engineer's review: fmin(fmax(u, lo), hi) has a derivative of 1/2 at a
    # tie, so at u = 0 and 17 m/s (where an MPC's speed bound is active, and at rest)
    # the Jacobian was half the model's; and it turned a NaN speed into lo
    x = ca.SX.sym("u")
    lo, hi = ship.speed_range
    for line in LINES:
        f = to_casadi(ship, line)
        slope = ca.Function("s", [x], [ca.jacobian(f(x, 1e6), x)])
        for end, inside in ((lo, lo + 1e-9), (hi, hi - 1e-9)):
            expected = float(ship.jacobian(end, line).A[0, 0])
            assert float(slope(end)) == pytest.approx(expected, rel=1e-12, abs=1e-16), (line, end)
            assert float(slope(end)) == pytest.approx(float(slope(inside)), rel=1e-6, abs=1e-10)
        assert np.isnan(float(f(np.nan, 1e6))), line
        assert np.isnan(float(casadi_resistance(ship, line)(np.nan))), line


def test_a_config_path_is_a_plant():
    # as the envs take one (a review: 'str' object has no attribute 'table')
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "configs" / "container_ship.yaml"
    ship = fs.load_model(path)
    assert float(to_casadi(path)(8.0, 1e6)) == float(to_casadi(ship)(8.0, 1e6))
    assert float(casadi_resistance(str(path))(8.0)) == float(casadi_resistance(ship)(8.0))
    with pytest.raises(ParameterError, match="model must be a fuzzyship.SurgeModel or the "
                                             "path of a YAML config"):
        to_casadi(None)


def test_bad_arguments_are_named(ship, boat):
    with pytest.raises(ParameterError, match="line must be one of"):
        to_casadi(ship, "middle")
    with pytest.raises(ParameterError, match="input must be one of"):
        to_casadi(ship, input="power")
    with pytest.raises(ParameterError, match="has no propeller"):
        to_casadi(boat, input="shaft_speed")
    with pytest.raises(ParameterError, match="symbol must be"):
        to_casadi(ship, symbol="DM")


@pytest.mark.parametrize("curve", ["power", "polynomial", "table"])
def test_exact_line_is_the_hull_curve(curve):
    model = probe_model("trimf", CURVES[curve])
    u = np.concatenate([speeds(model), [0.0, 1e-3], np.asarray(getattr(CURVES[curve], "speed",
                                                                          []))])
    got = np.array(casadi_resistance(model, "exact")(u)).ravel()
    assert_allclose(got, model.curve(u), rtol=1e-13, atol=1e-9)
    f = to_casadi(model, "exact")
    assert_allclose(np.array(f(u, 3e4)).ravel(), (3e4 - model.curve(u)) / model.total_mass,
                    rtol=1e-13, atol=1e-15)
    # and its derivative is the curve's, away from the table's knots
    x = ca.SX.sym("u")
    slope = ca.Function("s", [x], [ca.jacobian(casadi_resistance(model, "exact")(x), x)])
    inner = u[(u > 0.05) & (np.min(np.abs(u[:, None] - np.array([0.0, 3, 6, 9, 12])), 1) > 1e-6)]
    assert_allclose(np.array([float(slope(v)) for v in inner]), model.curve.derivative(inner),
                    rtol=1e-9)


def test_exact_line_refuses_a_black_box():
    with pytest.raises(ParameterError, match="black box"):
        to_casadi(probe_model("trimf", CURVES["callable"]), "exact")
