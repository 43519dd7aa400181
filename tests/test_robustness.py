"""Numerical robustness: hard cases are either handled or refused with a clear error.

"Handled" means the bounds enclose an independent reference, ``scipy``'s
``solve_ivp`` (DOP853) at ``rtol = 1e-11``, with no NaN anywhere. "Refused" means a
:class:`~fuzzyship.errors.FuzzyshipError` whose message says what is wrong, raised
quickly. The cases:

* stiff, fast dynamics (a 1e-6 kg "container ship"): refused up front for a normal
  horizon, handled on a horizon of a few hundred of its time constants;
* a very long horizon (1e6 s for the container ship): handled with adaptive steps,
  the bounds keep enclosing and settle on the bound models' equilibria;
* speeds near zero, where the slope of R goes to 0: handled; a ship at rest with no
  thrust stays at rest exactly;
* exponents near 1, where the secant and tangent nearly coincide: handled, band ~ 0;
* thrust that drives a bound out of the speed range: reported (``result.exits``,
  :class:`~fuzzyship.errors.DomainWarning`, ``result.valid``) or refused with
  ``on_exit='raise'``.
"""

from __future__ import annotations

import time
import warnings
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import fuzzyship as fs
import fuzzyship.simulate as simulate_module
from fuzzyship import DomainError, DomainWarning, Membership, ParameterError, PowerLaw

CONFIGS = Path(__file__).resolve().parents[1] / "configs"

#: Relative tolerance of the independent reference (the issue asks for <= 1e-10).
REFERENCE_RTOL = 1e-11
#: Slack [m/s per m/s of speed] allowed for the reference's own error in enclosure checks.
SLACK = 1e-9

# Son & Nomoto container ship, as in configs/container_ship.yaml
CONTAINER_CURVE = PowerLaw(6632.8, 2.0)  # [N]
CONTAINER_RANGE = (0.0, 17.0)  # [m/s]
CONTAINER_REGIMES = {
    "manoeuvring": Membership("trapmf", (0.0, 0.0, 5.0, 8.0)),
    "sea": Membership("trapmf", (5.0, 8.0, 17.0, 17.0)),
}


@cache
def container() -> fs.SurgeModel:
    return fs.load_model(CONFIGS / "container_ship.yaml")


def container_like(mass: float, curve=CONTAINER_CURVE, tolerance: float = 0.05):
    """The container ship's regimes and range with another mass [kg] or curve."""
    return fs.SurgeModel(mass=mass, curve=curve, speed_range=CONTAINER_RANGE,
                         tolerance=tolerance, regimes=CONTAINER_REGIMES)


def reference(model, thrust, t, u0, method="DOP853"):
    """The exact non-linear speed of ``m du/dt = T(t, u) - R(u)`` by solve_ivp."""
    m = model.total_mass
    force = thrust if callable(thrust) else (lambda tt, u: thrust)
    scale = max(1.0, *(abs(x) for x in model.speed_range))
    sol = solve_ivp(lambda tt, y: (force(tt, y) - model.curve(y)) / m, (t[0], t[-1]),
                    [u0], method=method, t_eval=t, rtol=REFERENCE_RTOL,
                    atol=1e-14 * scale)
    assert sol.success, sol.message
    return sol.y[0]


def assert_encloses(res, exact, what=""):
    """``lower <= exact <= upper`` up to the reference's own error, and no NaN."""
    for name in ("nominal", "lower", "upper", "numerical_margin"):
        assert np.all(np.isfinite(getattr(res, name))), f"{what}: NaN or inf in {name}"
    assert np.all(np.isfinite(exact)), f"{what}: NaN or inf in the reference"
    slack = SLACK * np.maximum(1.0, np.abs(exact))
    below = exact - res.lower  # >= 0
    above = res.upper - exact  # >= 0
    k, j = int(np.argmin(below + slack)), int(np.argmin(above + slack))
    assert np.all(below >= -slack), (
        f"{what}: lower bound {res.lower[k]!r} above the exact {exact[k]!r} at t = {res.t[k]}")
    assert np.all(above >= -slack), (
        f"{what}: upper bound {res.upper[j]!r} below the exact {exact[j]!r} at t = {res.t[j]}")


# -- stiff, fast dynamics -------------------------------------------------------------


def test_tiny_mass_is_refused_up_front():
    model = container_like(1e-6)  # time constant ~ 5e-12 s
    tau = model.total_mass / max(r.slope for r in model.rules)
    assert tau < 1e-11
    t = np.linspace(0.0, 100.0, 11)
    for kwargs in (dict(), dict(reference=True), dict(u0=np.array([0.0, 5.0]))):
        kwargs.setdefault("u0", 0.0)
        start = time.perf_counter()
        with pytest.raises(ParameterError, match=(
                rf"(?s)more than {simulate_module.MAX_STEPS} steps.*too fast for this "
                r"horizon.*time constant about 4\.59e-12 s.*Shorten t")):
            model.simulate(1e5, t, **kwargs)
        # refused before integrating, not after grinding through MAX_STEPS steps
        assert time.perf_counter() - start < 2.0, kwargs


def test_tiny_mass_is_refused_for_the_nominal_only_path_too():
    model = container_like(1e-6)
    with pytest.raises(ParameterError, match="too fast for this horizon"):
        simulate_module.nominal_only(model, 1e5, np.linspace(0.0, 100.0, 11), 0.0)


def test_tiny_mass_on_a_short_horizon_is_handled():
    model = container_like(1e-6)
    thrust = float(CONTAINER_CURVE(12.0))  # holds 12 m/s
    t = np.linspace(0.0, 2e-10, 201)  # ~30 time constants at 12 m/s
    res = model.simulate(thrust, t, 0.0)
    assert res.ok
    # an explicit reference overflows on its trial steps here: use an implicit one
    assert_encloses(res, reference(model, thrust, t, 0.0, method="Radau"), "1e-6 kg ship")
    assert res.lower[-1] <= 12.0 <= res.upper[-1]
    assert res.width[-1] < 2 * model.tolerance


def test_mass_scaling_is_time_scaling():
    # m du/dt = T - R(u): a ship 1e13 times lighter does the same in 1e13 times less
    # time, so the integrator must not care how small the time scale is
    ship = container_like(2.24e7)
    light = container_like(2.24e7 * 1e-13)
    thrust = float(CONTAINER_CURVE(12.0))
    t = np.linspace(0.0, 1500.0, 151)
    heavy_res = ship.simulate(thrust, t, 0.0)
    light_res = light.simulate(thrust, t * 1e-13, 0.0)
    np.testing.assert_allclose(light_res.nominal, heavy_res.nominal, rtol=0, atol=1e-7)
    # the bounds are widened by their (scaled) error estimates, which may differ a little
    margin = max(np.max(light_res.numerical_margin), np.max(heavy_res.numerical_margin))
    for name in ("lower", "upper"):
        np.testing.assert_allclose(getattr(light_res, name), getattr(heavy_res, name),
                                   rtol=0, atol=1e-7 + margin, err_msg=name)


# -- very long horizons ----------------------------------------------------------------


def test_long_horizon_encloses_and_settles(monkeypatch):
    model = container()
    thrust = float(CONTAINER_CURVE(12.0))  # the true steady speed is 12 m/s
    t = np.linspace(0.0, 1e6, 201)
    # fixed steps of 0.1 m / a_max (~10 s) would need ~1e5; adaptive ones far fewer
    monkeypatch.setattr(simulate_module, "MAX_STEPS", 20_000)
    res = model.simulate(thrust, t, 0.0)
    exact = reference(model, thrust, t, 0.0)
    assert res.ok and bool(np.all(res.valid))
    assert_encloses(res, exact, "1e6 s")
    # settled: the exact speed on its equilibrium, the bounds on their models' ones
    np.testing.assert_allclose(exact[-1], 12.0, rtol=0, atol=1e-9)
    eq_lower = model.equilibrium_speed(thrust, line="lower_bound")  # more resistance: slower
    eq_upper = model.equilibrium_speed(thrust, line="upper_bound")
    margin = res.numerical_margin[-1]
    # the margin sums the step error estimates (times MARGIN_SAFETY) over 1e6 s; it
    # must stay a small part of the band
    assert margin < 0.01 * res.width[-1], "the integration margin must stay small over 1e6 s"
    # (the integrator's own error, ~rtol * u, on top of the margin)
    np.testing.assert_allclose(res.lower[-1], eq_lower, rtol=0, atol=margin + 1e-7)
    np.testing.assert_allclose(res.upper[-1], eq_upper, rtol=0, atol=margin + 1e-7)
    late = t > 5e5
    for name in ("nominal", "lower", "upper"):
        drift = np.ptp(getattr(res, name)[late])
        assert drift < 1e-4, f"{name} still moves by {drift} m/s after 5e5 s"
    assert res.width[-1] < model.tolerance + 2 * margin


def test_long_horizon_with_the_propeller_is_handled():
    model = container()
    t = np.linspace(0.0, 1e6, 101)
    res = model.simulate(t=t, u0=0.0, shaft_speed=2.0, reference=True)  # 120 rpm
    assert res.ok
    assert_encloses(res, res.reference, "1e6 s at 120 rpm")
    np.testing.assert_allclose(res.reference[-1], 12.565, rtol=0, atol=1e-3)


# -- speeds near zero, where the slope of R goes to 0 ------------------------------------


def test_rest_with_zero_thrust_stays_at_rest_exactly():
    model = container()
    t = np.linspace(0.0, 1e5, 101)
    res = model.simulate(0.0, t, 0.0, reference=True)
    exact = reference(model, 0.0, t, 0.0)
    assert np.all(exact == 0.0) and np.all(res.reference == 0.0)
    # the upper-resistance line is the secant through (0, 0): the lower bound stays put
    assert np.all(res.lower == 0.0)
    assert res.exits == () and res.ok and bool(np.all(res.valid))
    assert_encloses(res, exact, "at rest")
    assert np.all(res.upper >= 0.0) and res.upper[-1] < model.worst_band


@pytest.mark.parametrize("u0", [5e-324, 1e-300, 1e-12, 1e-6, 1e-3])
def test_tiny_positive_speeds(u0):
    model = container()
    t = np.linspace(0.0, 2e4, 81)
    res = model.simulate(0.0, t, u0)
    assert res.exits == () and res.ok
    exact = reference(model, 0.0, t, u0)
    assert np.all(exact > 0.0), "R(u) > 0 for u > 0 decelerates, never stops, in finite time"
    assert_encloses(res, exact, f"u0 = {u0}")
    assert np.all(res.lower >= 0.0)


@pytest.mark.parametrize("thrust", [1e-6, 1.0, 1e3])
def test_a_small_push_from_rest(thrust):
    model = container()
    t = np.linspace(0.0, 1e4, 101)
    res = model.simulate(thrust, t, 0.0)
    assert res.ok
    assert_encloses(res, reference(model, thrust, t, 0.0), f"T = {thrust} N")


def _from_zero(exponent):
    curve = PowerLaw(100.0, exponent)
    return curve, fs.SurgeModel(
        mass=1000.0, curve=curve, speed_range=(0.0, 4.0), tolerance=0.02,
        regimes={"all": Membership("trapmf", (0.0, 0.0, 4.0, 4.0))})


def test_cubic_resistance_from_rest():
    # exponent 3: R' -> 0 quadratically at 0, so the dynamics stall there
    curve, model = _from_zero(3.0)
    t = np.linspace(0.0, 400.0, 201)
    for u0, thrust in ((0.0, 0.0), (1e-9, 0.0), (0.0, float(curve(2.0)))):
        res = model.simulate(thrust, t, u0)
        assert res.ok, (u0, thrust)
        assert_encloses(res, reference(model, thrust, t, u0), f"u0 {u0}, T {thrust}")
        if u0 == 0.0 and thrust == 0.0:
            assert np.all(res.lower == 0.0)


def test_concave_resistance_from_rest():
    # exponent 0.5: R' -> infinity at 0 and R is concave, so the secant through (0, 0)
    # is the *lower* line and the tangent above it has R_hi(0) > 0. Pushed, the ship is
    # handled; at rest with no thrust the lower bound (rightly below the true 0) leaves
    # the range, which is reported rather than hidden.
    curve, model = _from_zero(0.5)
    t = np.linspace(0.0, 400.0, 201)
    thrust = float(curve(2.0))
    res = model.simulate(thrust, t, 0.0)
    assert res.ok
    assert_encloses(res, reference(model, thrust, t, 0.0, method="Radau"), "pushed")
    with pytest.warns(DomainWarning, match="lower speed of scenario 0 left the speed range"):
        res = model.simulate(0.0, t, 0.0)
    assert "lower" in {e.trajectory for e in res.exits} and not res.ok
    assert np.all(res.upper >= 0.0) and np.all(np.isfinite(res.lower))
    assert not res.valid[-1]


# -- exponents near 1 -------------------------------------------------------------------

NEAR_ONE = [1.0, 1.0001, 0.9999, 1.001, 0.999, 1.0 + 1e-12, 1.0 - 1e-12]


@pytest.mark.parametrize("exponent", NEAR_ONE)
def test_linearize_and_partition_near_exponent_one(exponent):
    curve = PowerLaw(6632.8 * 17.0 ** (2.0 - exponent), exponent)  # same R(17) [N]
    for u_a, u_b in ((0.0, 17.0), (5.0, 8.0), (16.9, 17.0)):
        lin = fs.linearize(curve, u_a, u_b)
        values = [lin.slope, lin.secant_intercept, lin.tangent_intercept, lin.touch_point,
                  lin.upper_intercept, lin.lower_intercept, lin.speed_band]
        assert np.all(np.isfinite(values)), (exponent, u_a, u_b, values)
        assert lin.slope > 0
        # the band vanishes linearly with |exponent - 1| (it is ~6.3 |l - 1| m/s here)
        assert 0.0 <= lin.speed_band <= 7.0 * abs(exponent - 1.0) * (u_b - u_a) / 17.0 + 1e-12
        assert u_a <= lin.touch_point <= u_b
        # the lines bound R on the interval (to rounding)
        u = np.linspace(u_a, u_b, 1001)
        r = curve(u)
        tol = 1e-12 * np.max(np.abs(r)) + 1e-12
        assert np.all(lin.lower(u) <= r + tol) and np.all(r <= lin.upper(u) + tol)
        if exponent == 1.0:
            assert lin.speed_band == 0.0 and lin.upper_intercept == lin.lower_intercept
    p = fs.partition(curve, 0.0, 17.0, 0.05)
    np.testing.assert_array_equal(p, [0.0, 17.0])  # the whole range is one interval


@pytest.mark.parametrize("exponent", NEAR_ONE)
def test_model_near_exponent_one(exponent):
    curve = PowerLaw(6632.8 * 17.0 ** (2.0 - exponent), exponent)
    model = container_like(2.24e7, curve)
    assert model.worst_band <= 7.0 * abs(exponent - 1.0) + 1e-12
    assert model.a_priori_band <= 7.0 * abs(exponent - 1.0) + 1e-12
    u = np.linspace(0.0, 17.0, 1001)
    lo, hi = model.resistance_bounds(u)
    tol = 1e-9 * float(curve(17.0))
    assert np.all(lo <= curve(u) + tol) and np.all(curve(u) <= hi + tol)
    thrust = float(curve(12.0))
    t = np.linspace(0.0, 3000.0, 151)
    res = model.simulate(thrust, t, 0.0)
    assert res.ok
    exact = reference(model, thrust, t, 0.0)
    assert_encloses(res, exact, f"exponent {exponent}")
    width = res.width - 2 * res.numerical_margin
    assert np.max(width) <= model.a_priori_band + 1e-9
    if exponent == 1.0:  # a straight line: the model is exact
        np.testing.assert_allclose(res.nominal, exact, rtol=0, atol=1e-6)


# -- thrust that drives a bound out of the range -----------------------------------------


def _push_out():
    """Container ship from 12 m/s with more thrust than R(17): every speed leaves."""
    model = container()
    return model, 3e6, np.linspace(0.0, 3000.0, 301), 12.0


def test_exit_is_reported_with_a_warning():
    model, thrust, t, u0 = _push_out()
    with pytest.warns(DomainWarning, match=r"upper speed of scenario 0 left the speed range"):
        res = model.simulate(thrust, t, u0)
    hi = model.speed_range[1]
    kinds = {e.trajectory: e for e in res.exits}
    assert {"lower", "upper", "nominal"} <= set(kinds)
    assert not res.ok
    # the faster upper bound leaves first; each exit names when it crossed the end,
    # found inside the integration step, and from then on the speed is held at the end
    # (on_exit="warn" holds, as SurgeModel.step does): nothing is extrapolated
    assert kinds["upper"].time <= kinds["nominal"].time <= kinds["lower"].time
    for e in res.exits:
        arr = getattr(res, e.trajectory)
        assert e.speed == hi and t[0] < e.time < t[-1]  # the end it crossed
        assert np.all(arr[t < e.time] <= hi + 1e-9)
        after = t > e.time
        assert np.all(np.abs(arr[after] - hi) <= res.numerical_margin[after] + 1e-12)
    assert np.all(res.nominal[t > kinds["nominal"].time] == hi)
    # valid until the first exit, never again after it
    first = min(kinds["upper"].time, kinds["lower"].time)
    np.testing.assert_array_equal(res.valid, t < first)
    for name in ("nominal", "lower", "upper", "numerical_margin"):
        assert np.all(np.isfinite(getattr(res, name))), name
    # before the exit the bounds still enclose the exact speed
    exact = reference(model, thrust, t, u0)
    before = t < first
    assert np.all(res.lower[before] <= exact[before] + SLACK * exact[before])
    assert np.all(exact[before] <= res.upper[before] + SLACK * exact[before])


def test_exit_raises_with_on_exit_raise():
    model, thrust, t, u0 = _push_out()
    with pytest.raises(DomainError, match=(r"(?s)upper speed of scenario 0 left the speed "
                                           r"range at t = .* s \(through its end u = 17 m/s\).*"
                                           r"result\.exits")):
        model.simulate(thrust, t, u0, on_exit="raise")


def test_exit_below_the_range():
    model = container()
    t = np.linspace(0.0, 600.0, 61)
    with pytest.warns(DomainWarning, match="lower speed of scenario 0 left the speed range"):
        res = model.simulate(-1e5, t, 0.5)  # astern thrust: the ship would go astern
    assert not res.ok and not res.valid[-1] and res.valid[0]
    # recorded at the end it crossed, the bottom of the range (the step went on below)
    assert any(e.trajectory == "lower" and e.speed == 0.0 for e in res.exits)
    assert np.all(np.isfinite(res.lower)) and np.all(np.isfinite(res.upper))


def test_exit_in_one_scenario_leaves_the_others_valid():
    model = container()
    t = np.linspace(0.0, 3000.0, 101)
    with pytest.warns(DomainWarning):
        res = model.simulate(np.array([3e6, 5e5]), t, np.array([12.0, 5.0]))
    assert {e.scenario for e in res.exits} == {0}
    assert not res.valid[0, -1] and bool(np.all(res.valid[1]))
    assert_encloses(
        fs.SimulationResult(t, res.nominal[1], res.lower[1], res.upper[1], res.band, None, (),
                            res.numerical_margin[1], model),
        reference(model, 5e5, t, 5.0), "the scenario that stays inside")


def test_holding_the_top_speed_lets_only_the_faster_speeds_out():
    # thrust = R_hi(hi) holds the lower bound at hi exactly, and the nominal too (both
    # pass through the exact R at the end node); the upper bound (less resistance)
    # creeps out of the range, and its exit raises
    model = container()
    hi = model.speed_range[1]
    thrust = float(model.thrust_for_speed(hi, "lower_bound"))
    t = np.linspace(0.0, 600.0, 61)
    with pytest.raises(DomainError, match="upper speed of scenario 0 left the speed range"):
        model.simulate(thrust, t, hi, on_exit="raise")
    with pytest.warns(DomainWarning):
        res = model.simulate(thrust, t, hi)
    assert {e.trajectory for e in res.exits} == {"upper"}
    assert np.all(res.lower <= hi) and np.all(res.nominal <= hi + 1e-9) and not res.ok
    assert res.valid[0] and not np.any(res.valid[1:])


def test_a_table_reference_that_leaves_the_table_is_refused():
    # a table is not extrapolated: the exact reference cannot follow the ship out of it
    table = fs.TabulatedResistance([0.0, 5.0, 10.0, 17.0], CONTAINER_CURVE(
        np.array([0.0, 5.0, 10.0, 17.0])) + np.array([0.0, 1.0, 2.0, 3.0]))
    model = container_like(2.24e7, table)
    t = np.linspace(0.0, 3000.0, 31)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DomainWarning)
        # refused by the table itself (a trial stage) or by the reference's exit event
        with pytest.raises(DomainError, match=(r"(?s)(table's range|curve's domain) "
                                               r"\[0\.0, 17\.0\].*not extrapolated")):
            model.simulate(3e6, t, 12.0, reference=True)
        res = model.simulate(3e6, t, 12.0)  # without the reference: reported, no NaN
    assert not res.ok
    assert np.all(np.isfinite(res.upper)) and np.all(np.isfinite(res.lower))


def test_the_package_imports_without_docstrings():
    # a maintainer's review: SurgeModel.simulate's docstring, copied from simulate's on
    # import, made `python -OO -c "import fuzzyship"` fail
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-OO", "-c", "import fuzzyship"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
