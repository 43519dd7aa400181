"""Tests of fuzzyship.model: the Takagi-Sugeno surge model and its guarantees.

The invariants come from docs/ts_model.md: every rule's weight vanishes
outside the interval its lines were fitted on, normalised weights sum to one, so the
blended upper and lower lines enclose R(u) on the whole speed range; the blend's
derivative, linearization, local models, steady states and RK4 step agree with what
they are built from. The container-ship figures (7.33, 12.57 and 16.75 m/s at 70, 120
and 160 rpm) are those quoted for Fossen's MSS ``container.m`` (Son & Nomoto 1981).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy import optimize
from scipy.integrate import solve_ivp

from fuzzyship import blend, engine
from fuzzyship.config import load_model
from fuzzyship.curves import PolynomialResistance, PowerLaw, TabulatedResistance
from fuzzyship.errors import DomainError, DomainWarning, ParameterError
from fuzzyship.membership import Membership
from fuzzyship.model import LINES, Regime, SurgeModel
from fuzzyship.propulsion import rpm_to_rev_per_s
from fuzzyship.uncertainty import Uncertainty, line_rows

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def trap(*p):
    return Membership("trapmf", p)


def tri(*p):
    return Membership("trimf", p)


def gauss(mean, sigma):
    return Membership("gaussmf", (mean, sigma))


def two_regimes(lo, hi, a, b):
    """Manoeuvring up to ``b``, sea from ``a``: trapezoids overlapping on [a, b]."""
    return [Regime("manoeuvring", trap(lo, lo, a, b)), Regime("sea", trap(a, b, hi, hi))]


# A zoo of models: (curve, speed range, tolerance, regimes). Kept small so that every
# test can run over all of them.
ZOO = {
    "power-1.2": (PowerLaw(50.0, 1.2), (0.5, 6.0), 0.02, two_regimes(0.5, 6.0, 2.0, 3.5)),
    "power-2": (PowerLaw(1.0, 2.0), (1.0, 4.0), 0.05, two_regimes(1.0, 4.0, 2.0, 2.5)),
    "power-3.5-from-rest": (PowerLaw(0.2, 3.5), (0.0, 5.0), 0.05,
                            two_regimes(0.0, 5.0, 1.5, 3.0)),
    "power-astern": (PowerLaw(100.0, 2.0), (-3.0, 8.0), 0.05, [
        Regime("astern", trap(-3.0, -3.0, -0.5, 0.5)),
        Regime("manoeuvring", tri(-0.5, 2.0, 4.5)),
        Regime("sea", trap(3.0, 4.5, 8.0, 8.0)),
    ]),
    "polynomial-astern": (PolynomialResistance((0.7225, 1.3274, 5.8664)), (-0.3, 1.0), 0.01, [
        Regime("astern", trap(-0.3, -0.3, -0.1, 0.0)),
        Regime("manoeuvring", tri(-0.1, 0.15, 0.5)),
        Regime("sea", trap(0.15, 0.5, 1.0, 1.0)),
    ]),
    # a hump: steep, then nearly flat from 1 to 3 m/s, then steep again
    "table-hump": (TabulatedResistance([0.0, 1.0, 2.0, 3.0, 4.0, 5.0],
                                       [0.0, 5.0, 6.0, 6.5, 12.0, 30.0]), (0.0, 5.0), 0.2,
                   two_regimes(0.0, 5.0, 2.0, 3.0)),
    # concave, then convex: an inflection near 2 m/s
    "table-inflection": (TabulatedResistance([0.0, 0.5, 1.0, 2.0, 3.0, 3.5],
                                             [0.0, 3.0, 4.5, 5.5, 8.0, 12.0]), (0.0, 3.5), 0.05,
                         two_regimes(0.0, 3.5, 1.0, 2.0)),
    "table-astern": (TabulatedResistance([-2.0, -1.0, -0.3, 0.0, 0.5, 1.5, 3.0, 4.0],
                                         [-9.0, -2.5, -0.4, 0.0, 0.6, 2.0, 8.0, 16.0]),
                     (-2.0, 4.0), 0.05, [
                         Regime("astern", trap(-2.0, -2.0, -0.5, 0.2)),
                         Regime("ahead", trap(-0.5, 0.2, 4.0, 4.0)),
                     ]),
    "gaussian": (PowerLaw(2.0, 2.5), (0.5, 5.0), 0.02,
                 [Regime("slow", gauss(0.5, 1.5)), Regime("fast", gauss(5.0, 1.5))]),
    "mixed": (PowerLaw(3.0, 1.8), (0.0, 6.0), 0.03,
              [*two_regimes(0.0, 6.0, 2.0, 4.0), Regime("cruise", gauss(3.0, 0.5))]),
}

_CACHE: dict[str, SurgeModel] = {}


def zoo_model(name: str, mass: float = 250.0) -> SurgeModel:
    if name not in _CACHE:
        curve, rng, tol, regimes = ZOO[name]
        _CACHE[name] = SurgeModel(mass=mass, added_mass=0.2 * mass, curve=curve,
                                  speed_range=rng, tolerance=tol, regimes=regimes, name=name)
    return _CACHE[name]


@pytest.fixture(params=sorted(ZOO))
def model(request):
    return zoo_model(request.param)


@pytest.fixture(scope="module")
def paper():
    """The one-rule model of the worked example (2.1)-(2.4): R = y**2 on [1, 4]."""
    return load_model(CONFIGS / "paper_example.yaml")


@pytest.fixture(scope="module")
def container():
    return load_model(CONFIGS / "container_ship.yaml")


def grid(model, n=4001):
    """A dense grid of the range with every node and membership breakpoint on it."""
    lo, hi = model.speed_range
    pts = [np.linspace(lo, hi, n)]
    for r in model.regimes:
        pts.append(np.asarray(model.regime_nodes(r.name)))
        pts.append(np.asarray(r.membership.breakpoints, dtype=float))
    return np.unique(np.clip(np.concatenate(pts), lo, hi))


def kinks(model):
    """Speeds where the blend may have a kink: nodes and membership breakpoints."""
    out = []
    for r in model.regimes:
        out += list(model.regime_nodes(r.name)) + list(r.membership.breakpoints)
    return np.array(out)


def force_scale(model):
    lo, hi = model.speed_range
    return float(np.max(np.abs(model.curve(np.array([lo, hi])))))


# -- construction ----------------------------------------------------------------------


def test_rules_per_regime(model):
    names = [r.name for r in model.regimes]
    assert [r.regime for r in model.rules] == sorted(
        (r.regime for r in model.rules), key=names.index
    ), "rules are grouped by regime, in regime order"
    for regime in model.regimes:
        nodes = model.regime_nodes(regime.name)
        rules = [r for r in model.rules if r.regime == regime.name]
        assert np.all(np.diff(nodes) > 0)
        # one rule of weight 1 for a regime that meets the tolerance whole, else a hat per node
        assert len(rules) == (1 if len(nodes) == 2 else len(nodes))
        assert [r.index for r in rules] == list(range(len(rules)))
        if len(rules) > 1:
            assert [r.hat[1] for r in rules] == pytest.approx(list(nodes), abs=0)


def test_every_rule_band_within_tolerance(model):
    bands = [r.speed_band for r in model.rules]
    assert max(bands) <= model.tolerance * (1 + 1e-9)
    assert model.worst_band == max(bands)
    for r in model.rules:
        lin = r.linearization
        assert (lin.u_a, lin.u_b) == r.interval
        assert r.slope > 0 and r.lower_intercept <= r.nominal_intercept <= r.upper_intercept


def test_rule_interval_covers_the_support_of_its_weight(model):
    u = grid(model, 20001)
    for r in model.rules:
        a, b = r.interval
        w = r.weight(u)
        outside = (u < a) | (u > b)
        assert np.all(w[outside] == 0.0), f"rule {r.regime}[{r.index}] fires outside {r.interval}"
        assert np.all(w >= 0.0) and np.any(w > 0.0)
        # just outside the ends (on the range) the weight is exactly 0 too
        lo, hi = model.speed_range
        eps = 1e-9 * max(1.0, abs(a), abs(b))
        probe = np.array([x for x in (a - eps, b + eps) if lo <= x <= hi])
        assert np.all(r.weight(probe) == 0.0)


def test_normalised_weights_sum_to_one(model):
    u = grid(model)
    for weights in (model.rule_weights(u), model.regime_weights(u)):
        assert np.all(weights >= 0.0)
        assert_allclose(weights.sum(axis=0), 1.0, rtol=0, atol=1e-12)
    assert model.rule_weights(u).shape == (len(model.rules), len(u))
    assert model.regime_weights(u.reshape(1, -1)).shape == (len(model.regimes), 1, len(u))


def test_resistance_bounds_enclose_the_curve(model):
    u = grid(model, 20001)
    r = model.curve(u)
    lower, upper = model.resistance_bounds(u)
    nominal = model.resistance(u)
    tol = 1e-12 * force_scale(model)  # rounding of the blend
    assert np.all(lower <= r + tol), f"min(R - lower) = {np.min(r - lower)!r} N"
    assert np.all(r <= upper + tol), f"min(upper - R) = {np.min(upper - r)!r} N"
    assert np.all((lower <= nominal + tol) & (nominal <= upper + tol))


def test_nominal_is_exact_at_the_nodes_and_at_rest(model):
    """Each rule's nominal line passes through R at its peak node, so where one regime
    fires alone the nominal is exact at that regime's nodes; a node at 0 makes
    R_nom(0) = 0 exactly, with no drift at zero thrust (issue 12, item 4)."""
    tol = 1e-12 * force_scale(model)
    for r in model.rules:
        assert r.lower_intercept <= r.nominal_intercept <= r.upper_intercept
        if r.hat is not None:
            p = r.hat[1]
            assert r.nominal_speed == p
            assert r.slope * p + r.nominal_intercept == pytest.approx(
                float(model.curve(p)), abs=tol)
    checked = 0
    for i, regime in enumerate(model.regimes):
        nodes = np.array(model.regime_nodes(regime.name))
        alone = model.regime_weights(nodes)[i] == 1.0
        if len(nodes) > 2 and alone.any():
            assert_allclose(model.resistance(nodes[alone]), model.curve(nodes[alone]),
                            rtol=0, atol=tol, err_msg=regime.name)
            checked += 1
    lo, hi = model.speed_range
    if lo <= 0.0 <= hi:
        assert model.resistance(0.0) == 0.0
        assert model.equilibrium_speed(0.0) == 0.0
        assert model.derivative(0.0, 0.0, 0.0) == 0.0


def test_blend_equals_rule_weights_times_rule_lines(model):
    """The compiled per-cell quadratics are the weighted rule lines, built two ways."""
    u = grid(model, 3001)
    w = model.rule_weights(u)
    lower, upper = model.resistance_bounds(u)
    tol = 1e-12 * force_scale(model)
    def nominal(r, x):
        return r.slope * x + r.nominal_intercept

    for value, line in ((model.resistance(u), "nominal"), (lower, "lower"), (upper, "upper")):
        direct = sum(wi * (nominal(r, u) if line == "nominal" else
                           getattr(r.linearization, line)(u))
                     for wi, r in zip(w, model.rules, strict=True))
        assert_allclose(value, direct, rtol=0, atol=tol, err_msg=line)


def test_derived_figures(model):
    rules = model.rules
    assert model.force_gap == max(r.linearization.force_band for r in rules)
    u = grid(model, 20001)
    lower, upper = model.resistance_bounds(u)
    assert np.max(upper - lower) <= model.force_gap * (1 + 1e-12)
    s = model.contraction_rate
    # s may not exceed the smallest difference quotient of the bound it is taken from
    q = [np.min(np.diff(f) / np.diff(u)) for f in (lower, upper)]
    assert s <= max(q) * (1 + 1e-9) + 1e-12
    if s > 0:
        assert model.a_priori_band == pytest.approx(model.force_gap / s, rel=1e-15)
    else:
        assert model.a_priori_band == math.inf
    t = np.linspace(0.0, 50.0 * model.total_mass / max(r.slope for r in rules), 200)
    band = model.band(t)
    assert band[0] == 0.0 and np.all(np.diff(band) >= 0)
    if s > 0:
        assert np.all(band <= model.a_priori_band * (1 + 1e-12))


def test_band_without_contraction_grows_to_inf_quietly():
    """A hump can make the blend's slope negative somewhere (s < 0): the a-priori band
    then has no limit and overflows to inf, without a numpy warning."""
    model = zoo_model("table-hump")
    assert model.contraction_rate < 0 and model.a_priori_band == math.inf
    t = np.array([0.0, 1.0, 1e4, 1e9])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        band = model.band(t)
    assert band[0] == 0.0 and np.all(np.diff(band) > 0) and band[-1] == math.inf


def test_one_rule_figures_are_the_papers(paper):
    """Range [1, 4] of y**2: a = 5, b = -4, B = -6.25, band (b - B)/a = 0.45 (2.3)-(2.4)."""
    (rule,) = paper.rules
    assert rule.slope == pytest.approx(5.0, rel=1e-15)
    assert rule.upper_intercept == pytest.approx(-4.0, rel=1e-15)
    assert rule.lower_intercept == pytest.approx(-6.25, rel=1e-15)
    assert paper.worst_band == pytest.approx(0.45, rel=1e-15)
    assert paper.contraction_rate == rule.slope  # one straight line: exactly its slope
    assert paper.a_priori_band == pytest.approx(0.45, rel=1e-15)
    t = np.array([0.0, 0.1, 1.0, 4.0])
    assert_allclose(paper.band(t), 0.45 * -np.expm1(-5.0 * t), rtol=1e-14)


# -- derivative, linearization, local models --------------------------------------------


@pytest.mark.parametrize("line", LINES)
def test_analytic_derivative_matches_finite_differences(model, line):
    lo, hi = model.speed_range
    h = 1e-5 * (hi - lo)
    u = np.linspace(lo + 2 * h, hi - 2 * h, 1501)
    k = kinks(model)
    smooth = np.min(np.abs(u[:, None] - k[None, :]), axis=1) > 3 * h
    u = u[smooth]
    if line == "nominal":
        def f(x):
            return model.resistance(x)
    else:
        def f(x):
            return model.resistance_bounds(x)[line == "lower_bound"]  # its upper resistance
    fd = (f(u + h) - f(u - h)) / (2 * h)
    d = model.resistance_derivative(u, line=line)
    scale = float(np.max(np.abs(d)))
    assert_allclose(d, fd, rtol=0, atol=1e-6 * scale, err_msg=f"{model.name} {line}")


@pytest.mark.parametrize("line", LINES)
def test_linearize_is_the_jacobian_of_the_blend(model, line):
    lo, hi = model.speed_range
    m = model.total_mass
    for u0 in np.linspace(lo, hi, 7):
        lin = model.jacobian(float(u0), line=line)
        dr = float(model.resistance_derivative(u0, line=line))
        r0 = float(model.thrust_for_speed(u0, line=line))
        assert lin.A[0, 0] == pytest.approx(-dr / m, rel=1e-12, abs=1e-300)
        assert lin.B[0, 0] == 1.0 / m and lin.C[0, 0] == 1.0 and lin.D[0, 0] == 0.0
        # the equilibrium thrust T0 = R_line(u0) makes the affine model stationary at u0
        assert lin.A[0, 0] * u0 + lin.B[0, 0] * r0 + lin.affine == pytest.approx(
            0.0, abs=1e-12 * abs(r0 / m) + 1e-300)
        assert lin.regime == model.dominant_regime(float(u0))


def test_jacobian_rejects_an_unknown_line(paper):
    with pytest.raises(ParameterError, match="line must be one of"):
        paper.jacobian(2.0, line="secant")
    with pytest.raises(DomainError, match="outside the model's speed_range"):
        paper.jacobian(4.5)


def test_linearizing_a_line_gives_it_back(paper):
    """One rule: the blend is the midline 5y - 5.125 itself, so A and affine are exact."""
    (local,) = paper.local_models()
    for u0 in (1.0, 2.5, 4.0):
        lin = paper.jacobian(u0)
        assert lin.A[0, 0] == pytest.approx(local.A[0, 0], rel=1e-14)
        assert lin.affine == pytest.approx(local.affine, rel=1e-14)
    assert local.affine == pytest.approx(5.125, rel=1e-15)  # -(b + B)/2 of (2.3)-(2.4)


def test_local_models_match_the_rule_lines(model):
    m = model.total_mass
    rng = np.random.default_rng(3)
    locals_ = model.local_models()
    assert len(locals_) == len(model.rules)
    for loc, r in zip(locals_, model.rules, strict=True):
        assert (loc.regime, loc.interval) == (r.regime, r.interval)
        assert loc.A[0, 0] == -r.slope / m and loc.B[0, 0] == 1.0 / m
        u = rng.uniform(*r.interval, 5)
        T = rng.uniform(-1.0, 1.0, 5) * force_scale(model)
        lin = r.linearization

        def nominal(x, r=r):
            return r.slope * x + r.nominal_intercept

        for affine, line in ((loc.affine, nominal), (loc.affine_lower_speed, lin.upper),
                             (loc.affine_upper_speed, lin.lower)):
            assert_allclose(loc.A[0, 0] * u + loc.B[0, 0] * T + affine, (T - line(u)) / m,
                            rtol=1e-12, atol=1e-12 * force_scale(model) / m)


def test_local_model_is_the_blend_where_one_rule_fires_alone(model):
    """At a node where a single rule has weight 1, the TS derivative is that rule's."""
    w_nodes = grid(model, 11)
    w = model.rule_weights(w_nodes)
    locals_ = model.local_models()
    checked = 0
    for j, u in enumerate(w_nodes):
        i = int(np.argmax(w[:, j]))
        if w[i, j] == 1.0:
            loc = locals_[i]
            T = 0.3 * force_scale(model)
            expect = loc.A[0, 0] * u + loc.B[0, 0] * T + loc.affine
            assert model.derivative(0.0, float(u), T) == pytest.approx(expect, rel=1e-12,
                                                                       abs=1e-12)
            checked += 1
    if checked == 0:
        assert any(r.membership.core is None or r.membership.support == (-math.inf, math.inf)
                   for r in model.regimes)
        pytest.skip("overlapping Gaussian regimes: no speed where one rule fires alone")


# -- steady states ---------------------------------------------------------------------


@pytest.mark.parametrize("line", LINES)
def test_equilibrium_and_thrust_for_speed_round_trip(model, line):
    """``equilibrium_speed(thrust_for_speed(u)) == u`` where that thrust is met only once.

    A blend of lines need not be monotone: near rest for a flat power law, or on the
    flat stretch of a hump, it may dip by a hair, and a thrust then has several steady
    speeds. There any root is acceptable; its thrust must still be the one asked for.
    """
    lo, hi = model.speed_range
    u_grid = grid(model, 4001)
    r_grid = model.thrust_for_speed(u_grid, line=line)
    for u in np.linspace(lo, hi, 9):
        thrust = float(model.thrust_for_speed(u, line=line))
        root = model.equilibrium_speed(thrust, line=line)
        assert float(model.thrust_for_speed(root, line=line)) == pytest.approx(
            thrust, abs=1e-12 * force_scale(model))
        crossings = np.count_nonzero(np.diff(np.sign(r_grid - thrust)) != 0)
        if crossings <= 1:
            assert root == pytest.approx(u, abs=1e-9 * max(1.0, abs(u)))


def test_equilibrium_bounds_enclose_the_true_steady_speed(model):
    lo, hi = model.speed_range
    r_lo, r_hi = (float(x) for x in model.curve(np.array([lo, hi])))
    u_hi_line, u_lo_line = model.thrust_for_speed(np.array([lo, hi]), "lower_bound")
    u_lo_l, u_hi_l = model.thrust_for_speed(np.array([lo, hi]), "upper_bound")
    # thrusts with a steady speed inside the range on every line
    t_min = max(r_lo, u_hi_line, u_lo_l)
    t_max = min(r_hi, u_lo_line, u_hi_l)
    u = grid(model, 4001)
    monotone = all(np.all(np.diff(model.thrust_for_speed(u, line)) > 0)
                   for line in ("lower_bound", "upper_bound"))
    for thrust in np.linspace(t_min, t_max, 25):
        true = optimize.brentq(lambda u, T=thrust: float(model.curve(u)) - T, lo, hi,
                               xtol=1e-14)
        slow = model.equilibrium_speed(thrust, line="lower_bound")
        fast = model.equilibrium_speed(thrust, line="upper_bound")
        nominal = model.equilibrium_speed(thrust)
        # R_lo <= R <= R_hi and R increasing: *every* root of R_hi = T lies at or below
        # the true steady speed and every root of R_lo = T above it, monotone blend or not
        tol = 1e-10 * max(1.0, abs(true))
        assert slow <= true + tol <= fast + 2 * tol, (thrust, slow, true, fast)
        if monotone:  # then R_lo <= R_nom <= R_hi orders the roots of the nominal too
            assert slow - tol <= nominal <= fast + tol


def test_equilibrium_out_of_range_thrust(paper):
    with pytest.raises(DomainError, match="has no steady speed in speed_range"):
        paper.equilibrium_speed(20.0)
    with pytest.raises(ParameterError, match="line must be one of 'nominal', 'lower_bound' or "
                                             "'upper_bound', got 'middle'"):
        paper.equilibrium_speed(9.0, line="middle")


# -- the plant interface: derivative and step ---------------------------------------------


@pytest.mark.parametrize("line", LINES)
def test_scalar_derivative_equals_vector_path(model, line):
    u = grid(model, 1001)
    thrust = 0.4 * force_scale(model)
    vec = model.derivative(0.0, u, thrust, line=line)
    one = np.array([model.derivative(0.0, float(x), thrust, line=line) for x in u])
    scale = force_scale(model) / model.total_mass
    assert_allclose(one, vec, rtol=0, atol=1e-12 * scale)
    direct = blend.evaluate(model.table, u, LINES.index(line))
    assert_allclose(vec, (thrust - direct) / model.total_mass, rtol=0, atol=1e-12 * scale)


def test_derivative_with_feedback_thrust(model):
    u = grid(model, 101)

    def thrust(t, v):
        return 0.5 * force_scale(model) - 0.1 * v * force_scale(model)

    expect = (thrust(1.0, u) - model.resistance(u)) / model.total_mass
    assert_allclose(model.derivative(1.0, u, thrust), expect, rtol=1e-13, atol=1e-300)


def _fine_reference(model, u0, thrust, t_end, line="nominal"):
    """solve_ivp on the blended model itself (DOP853, rtol 1e-12), restarted at every
    kink of the blend it crosses: a step across one can fool the error estimate (on
    table-astern, one atol gave 2e-6 m/s of error at t_end where the others agree to
    1e-11)."""
    li = LINES.index(line)

    def rhs(_t, y):
        return (thrust - blend.evaluate(model.table, y, li)) / model.total_mass

    ahead = list(model.table.kinks)
    t, y = 0.0, float(u0)
    while True:
        events = [lambda _t, yy, k=k: yy[0] - k for k in ahead]
        for ev in events:
            ev.terminal = True
        sol = solve_ivp(rhs, (t, t_end), [y], method="DOP853", rtol=1e-12,
                        atol=1e-14 * max(1.0, abs(u0)), events=events or None)
        assert sol.status >= 0, sol.message
        t, y = float(sol.t[-1]), float(sol.y[0, -1])
        if sol.status == 0:
            return y
        hit = next(i for i, te in enumerate(sol.t_events) if te.size)
        y = float(ahead.pop(hit))  # the event's speed is the kink itself


def test_step_matches_simulate_nominal_and_a_fine_reference(model):
    lo, hi = model.speed_range
    m = model.total_mass
    tau = m / max(r.slope for r in model.rules)
    thrust = float(model.curve(lo + 0.6 * (hi - lo)))
    u0 = lo + 0.1 * (hi - lo)
    dt = 0.25 * tau
    t = dt * np.arange(41)
    u, path = u0, [u0]
    for _ in t[1:]:
        u = model.step(u, thrust, dt)
        path.append(u)
    nominal = model.simulate(thrust, t, u0).nominal
    ref = _fine_reference(model, u0, thrust, t[-1])
    # simulate's adaptive Dormand-Prince (rtol 1e-10) is close to the fine reference
    assert nominal[-1] == pytest.approx(ref, abs=1e-8 * (hi - lo))
    # RK4 with h a/m <= 0.1 is only second order across a kink of the blend (a node or
    # a membership corner): measured errors are 2e-7 to 2.4e-6 of the range
    assert_allclose(path, nominal, rtol=0, atol=5e-6 * (hi - lo))
    assert path[-1] == pytest.approx(ref, abs=5e-6 * (hi - lo))


def test_step_converges_to_the_fine_reference(model):
    lo, hi = model.speed_range
    tau = model.total_mass / max(r.slope for r in model.rules)
    thrust = float(model.curve(lo + 0.6 * (hi - lo)))
    u0 = lo + 0.1 * (hi - lo)
    ref = _fine_reference(model, u0, thrust, 3 * tau)
    errors = []
    for dt in (0.1 * tau, 0.01 * tau):
        u = u0
        for _ in range(round(3 * tau / dt)):
            u = model.step(u, thrust, dt)
        errors.append(abs(u - ref))
    assert errors[1] <= max(1e-7 * (hi - lo), 0.1 * errors[0]), errors


@pytest.mark.parametrize("line", ["lower_bound", "upper_bound"])
def test_step_of_the_bounding_lines(model, line):
    lo, hi = model.speed_range
    tau = model.total_mass / max(r.slope for r in model.rules)
    thrust = float(model.curve(lo + 0.5 * (hi - lo)))
    u0 = lo + 0.3 * (hi - lo)
    u = u0
    for _ in range(20):
        u = model.step(u, thrust, 0.5 * tau, line=line)
    assert u == pytest.approx(_fine_reference(model, u0, thrust, 10 * tau, line),
                              abs=1e-6 * (hi - lo))


def test_stepped_bounds_of_a_linear_resistance_enclose_its_closed_form():
    # R = a u is its own secant and tangent: every line is R, so the bounds meet the
    # true ship and only their margin keeps the integrator's error on the outer side
    # (unwidened: up to 9e-10 m/s inside over these 200 steps)
    a = 2.0
    ship = SurgeModel(mass=3.0, added_mass=0.0, curve=PolynomialResistance((a,)),
                      speed_range=(0.0, 5.0), tolerance=0.05,
                      regimes=two_regimes(0.0, 5.0, 2.0, 3.0))
    m = ship.total_mass
    lines = ["nominal", "lower_bound", "upper_bound"]
    for thrust in (1.0, 3.3, 7.77, 9.1):
        for u0 in (0.1, 2.5, 4.9):
            for dt in (0.05, 0.3, 1.7, 10.0):
                both = np.full(3, u0)  # the array path
                low = up = u0  # the scalar path
                for k in range(1, 201):
                    both = ship.step(both, thrust, dt, line=lines)
                    low = ship.step(low, thrust, dt, line="lower_bound")
                    up = ship.step(up, thrust, dt, line="upper_bound")
                    exact = thrust / a + (u0 - thrust / a) * math.exp(-a * k * dt / m)
                    assert both[1] <= exact <= both[2], (thrust, u0, dt, k)
                    assert low <= exact <= up, (thrust, u0, dt, k)
                # and the margins stay small (measured: at most 8e-9 m/s, for dt = 10 s,
                # six time constants, where each step takes many integration steps)
                assert both[2] - both[1] < 1e-7


def test_step_is_side_effect_free(model):
    before = {f.name: getattr(model, f.name) for f in dataclasses.fields(model)}
    u = np.linspace(*model.speed_range, 5)
    u_copy = u.copy()
    thrust = np.full(5, 0.3 * force_scale(model))
    a = model.step(u, thrust, 0.1)
    b = model.step(u, thrust, 0.1)
    assert np.array_equal(a, b)
    assert np.array_equal(u, u_copy)
    for name, value in before.items():
        assert getattr(model, name) is value, name
    with pytest.raises(dataclasses.FrozenInstanceError):
        model.mass = 1.0


def test_step_broadcasts_and_agrees_with_the_scalar_path(model):
    lo, hi = model.speed_range
    f = force_scale(model)
    dt = 0.3 * model.total_mass / max(r.slope for r in model.rules)
    u = np.linspace(lo, hi, 3)
    T = np.array([0.1, 0.5, 0.9]) * f
    cases = [
        (u, 0.5 * f, (3,)),
        (float(u[1]), T, (3,)),
        (u.reshape(3, 1), T.reshape(1, 3), (3, 3)),
        (u.reshape(3, 1, 1), T.reshape(1, 1, 3), (3, 1, 3)),
    ]
    for uu, tt, shape in cases:
        out = model.step(uu, tt, dt)
        assert np.shape(out) == shape
        bu, bt = np.broadcast_arrays(uu, tt)
        scalar = np.array([model.step(float(x), float(y), dt) for x, y in
                           zip(bu.ravel(), bt.ravel(), strict=True)]).reshape(shape)
        assert_allclose(out, scalar, rtol=0, atol=1e-12 * max(1.0, abs(lo), abs(hi)))
    assert isinstance(model.step(float(u[0]), float(T[0]), dt), float)


def test_step_rejects_bad_input(paper):
    with pytest.raises(ParameterError, match="dt must be"):
        paper.step(2.0, 1.0, 0.0)
    with pytest.raises(ParameterError, match="dt must be"):
        paper.step(np.array([2.0]), 1.0, -1.0)
    with pytest.raises(DomainError, match="outside the model's speed_range"):
        paper.step(5.0, 1.0, 0.1)
    with pytest.raises(ParameterError, match="must be finite"):
        paper.step(2.0, math.nan, 0.1)
    with pytest.raises(ParameterError, match="line must be one of"):
        paper.step(2.0, 1.0, 0.1, line="tangent")


# -- the container ship --------------------------------------------------------------------


QUOTED_STEADY_SPEEDS = {70.0: 7.33, 120.0: 12.57, 160.0: 16.75}  # [rpm -> m/s], 2 decimals


@pytest.mark.parametrize("rpm", sorted(QUOTED_STEADY_SPEEDS))
def test_container_ship_steady_speeds(container, rpm):
    prop = container.propeller
    n = rpm_to_rev_per_s(rpm)
    lo, hi = container.speed_range

    def steady(resistance):
        return optimize.brentq(lambda u: float(prop.net_thrust(u, n) - resistance(u)), lo, hi,
                               xtol=1e-13)

    exact = steady(container.curve)
    slow = steady(lambda u: container.thrust_for_speed(u, "lower_bound"))
    fast = steady(lambda u: container.thrust_for_speed(u, "upper_bound"))
    assert exact == pytest.approx(QUOTED_STEADY_SPEEDS[rpm], abs=0.01)
    assert slow <= exact <= fast
    assert fast - slow <= container.worst_band

    # by simulation: from rest (or near the top speed), 40 time constants of ~120 s
    t = np.linspace(0.0, 5000.0, 51)
    res = container.simulate(shaft_speed=n, t=t, u0=0.5 * QUOTED_STEADY_SPEEDS[rpm],
                             reference=True)
    assert res.ok
    assert res.reference[-1] == pytest.approx(exact, abs=1e-8)
    assert res.lower[-1] <= exact <= res.upper[-1]
    # settled on the bounding models' own equilibria, up to the (widened) margin
    margin = res.numerical_margin[-1]
    assert margin < 1e-4
    assert res.lower[-1] == pytest.approx(slow, abs=1e-6 + margin)
    assert res.upper[-1] == pytest.approx(fast, abs=1e-6 + margin)
    assert res.lower[-1] <= slow + 1e-6 and res.upper[-1] >= fast - 1e-6


# -- errors at construction -----------------------------------------------------------------


def build(**changes):
    kwargs = dict(mass=100.0, curve=PowerLaw(1.0, 2.0), speed_range=(0.0, 10.0), tolerance=0.1,
                  regimes=two_regimes(0.0, 10.0, 3.0, 5.0))
    kwargs.update(changes)
    return SurgeModel(**kwargs)


def test_errors_are_value_errors():
    assert issubclass(ParameterError, ValueError) and issubclass(DomainError, ValueError)


@pytest.mark.parametrize("regimes, match", [
    ([Regime("slow", trap(0.0, 0.0, 2.0, 3.0)), Regime("fast", trap(4.0, 5.0, 10.0, 10.0))],
     r"no regime fires at u = 3\.0 m/s \(the memberships of regimes \['slow', 'fast'\] sum "
     r"to 0 there\): 'slow' \(regimes\[0\]\) ends at 3\.0 m/s; 'fast' \(regimes\[1\]\) starts"),
    ([Regime("slow", trap(-1.0, 0.0, 5.0, 8.0)), Regime("fast", trap(5.0, 8.0, 10.0, 10.0))],
     r"regime 'slow': membership support \[-1\.0, 8\.0\] m/s leaves speed_range"),
    ([Regime("slow", trap(0.0, 0.0, 5.0, 8.0)), Regime("fast", trap(5.0, 8.0, 10.0, 12.0))],
     r"regime 'fast': membership support .* leaves speed_range"),
    ([Regime("sea", trap(0.0, 0.0, 5.0, 8.0)), Regime("sea", trap(5.0, 8.0, 10.0, 10.0))],
     r"regime name 'sea' is used twice"),
    ([], "regimes must hold at least one regime"),
    ("sea", "regimes must be a sequence of Regime"),
    ([trap(0.0, 0.0, 10.0, 10.0)], "regimes must hold Regime objects"),
    ([Regime("slow", trap(0.0, 0.0, 10.0, 10.0), nodes=(0.0, 5.0, 9.0))],
     r"regime 'slow': nodes must run from 0\.0 to 10\.0"),
    ([Regime("slow", trap(0.0, 0.0, 10.0, 10.0), nodes=(0.0, 10.0))],
     r"regime 'slow': rule on \[0\.0, 10\.0\] m/s has speed band .* above tolerance"),
])
def test_construction_errors_in_regimes(regimes, match):
    with pytest.raises(ParameterError, match=match):
        build(regimes=regimes)


@pytest.mark.parametrize("changes, match", [
    ({"mass": 0.0}, "mass must be finite and > 0, got 0.0"),
    ({"mass": -5.0}, "mass must be finite and > 0"),
    ({"mass": math.nan}, "mass must be finite and > 0"),
    ({"mass": "heavy"}, "mass must be a real number"),
    ({"added_mass": -1.0}, "added_mass must be finite and >= 0"),
    ({"tolerance": 0.0}, "tolerance must be finite and > 0"),
    ({"tolerance": math.inf}, "tolerance must be finite and > 0"),
    ({"speed_range": (5.0, 1.0)}, "speed_range must have low < high"),
    ({"speed_range": (2.0, 2.0)}, "speed_range must have low < high"),
    ({"speed_range": (1.0,)}, r"speed_range must be a pair \(low, high\)"),
    ({"speed_range": (math.nan, 10.0)}, r"speed_range\[0\] must be finite"),
    ({"curve": TabulatedResistance([0.0, 5.0, 8.0], [0.0, 25.0, 64.0])},
     r"speed_range \[0\.0, 10\.0\] m/s leaves the resistance curve's domain \[0\.0, 8\.0\]"),
    ({"propeller": "screw"}, "propeller must be a fuzzyship.Propeller"),
])
def test_construction_errors_in_parameters(changes, match):
    with pytest.raises(ParameterError, match=match):
        build(**changes)


@pytest.mark.parametrize("name, params, match", [
    ("", trap(0, 0, 1, 1), "regime name must be a non-empty string"),
    ("sea", (0, 0, 1, 1), "membership must be a fuzzyship.Membership"),
])
def test_regime_errors(name, params, match):
    with pytest.raises(ParameterError, match=match):
        Regime(name, params)
    with pytest.raises(ParameterError, match="nodes must be >= 2 strictly increasing"):
        Regime("sea", trap(0, 0, 1, 1), nodes=(0.0, 0.5, 0.5, 1.0))


def test_evaluation_outside_the_range_is_refused(paper):
    for f in (paper.resistance, paper.resistance_bounds, paper.rule_weights,
              paper.regime_weights, paper.resistance_derivative, paper.thrust_for_speed):
        with pytest.raises(DomainError, match=r"u = 0\.5 m/s is outside the model's speed_range"):
            f(np.array([2.0, 0.5]))
    with pytest.raises(DomainError, match="outside the model's speed_range"):
        paper.derivative(0.0, 4.0001, 1.0)
    with pytest.raises(ParameterError, match="line must be one of"):
        paper.resistance_derivative(2.0, line="secant")


def test_mapping_of_regimes_is_accepted():
    m = build(regimes={"slow": trap(0.0, 0.0, 3.0, 5.0), "fast": trap(3.0, 5.0, 10.0, 10.0)})
    assert [r.name for r in m.regimes] == ["slow", "fast"]


HUMP_TABLES = {
    # greedy reach proposed nodes out of order (band does not grow with the interval)
    "unsorted": ([0.030010022, 0.033304378, 0.047150730, 0.077156043, 0.131810047,
                  0.212950266, 0.495179091, 0.505685531, 0.534060077],
                 [0.0, 0.000295615, 0.004986693, 0.005674706, 0.008077602, 0.050927460,
                  0.187844536, 0.194132558, 0.237789250], 0.021374428756),
    # a flat start: [lo, reach(lo)] meets the tolerance, its first half does not (its
    # secant is flatter, so its speed band is wider)
    "half-too-wide": ([0.3220410673165183, 0.35203403298258373, 0.3770330363038054,
                       0.40400038521487863, 0.456302775687473, 0.5210283493034271,
                       0.5899745940945259, 0.7713692397352732, 0.7830835868961976,
                       0.8156877839328788, 0.9040866495707836, 0.9482685643428723],
                      [0.0, 0.09292417814220885, 0.7909171006542763, 1.0211362965007034,
                       1.7178779990191275, 3.2050917809541923, 5.556905072939067,
                       21.0953728359837, 21.289585932755756, 24.910241681336043,
                       43.11241410718212, 43.664366550826344], 0.030520433101060153),
}


@pytest.mark.parametrize("name", sorted(HUMP_TABLES))
def test_hump_tables_build_a_valid_model(name):
    """Tables found by benchmarks/stress.py whose speed band does not grow with the
    interval, which the staggered reach of partition.rule_nodes assumes; its repair
    step must still give increasing nodes, every band within tolerance and the
    enclosure (these two were refused before the repair existed).
    """
    speed, force, tol = HUMP_TABLES[name]
    curve = TabulatedResistance(speed, force)
    lo, hi = speed[0], speed[-1]
    m = SurgeModel(mass=1e4, curve=curve, speed_range=(lo, hi), tolerance=tol,
                   regimes=[Regime("all", gauss(0.5 * (lo + hi), hi - lo))])
    assert np.all(np.diff(m.regime_nodes("all")) > 0)
    assert m.worst_band <= tol * (1 + 1e-9)
    u = np.linspace(lo, hi, 5001)
    lower, upper = m.resistance_bounds(u)
    assert np.all(lower <= curve(u) + 1e-12) and np.all(curve(u) <= upper + 1e-12)


# found by tests/test_properties.py: polynomial root finding lost the touch speed when
# the top coefficient was negligible; line_extrema now brackets the root instead
@pytest.mark.parametrize("cubic", [1e-16, 1e-30])
def test_polynomial_with_a_negligible_top_coefficient_is_still_enclosed(cubic):
    """R = 0.1 u|u| + cubic u^3 is, for all practical purposes, 0.1 u|u|: its bounding
    lines must still enclose it (with cubic = 1e-8 they do, to 1e-12 N)."""
    curve = PolynomialResistance((0.0, 0.1, cubic))
    m = SurgeModel(mass=1.0, curve=curve, speed_range=(-0.5, 1.0), tolerance=0.2,
                   regimes=[Regime("astern", gauss(-0.5, 1.5)), Regime("ahead", gauss(1.0, 1.5))])
    u = np.linspace(-0.5, 1.0, 10001)
    lower, upper = m.resistance_bounds(u)
    assert np.all(lower <= curve(u) + 1e-12) and np.all(curve(u) <= upper + 1e-12)


# -- the a-priori band above a speed (docs/band.md) -------------------------------------


def zoo_uncertainty(model) -> dict:
    """Resistance factor, extra force and current intervals that suit ``model``: a
    current of either sign with an astern range, else one that only slows the water."""
    lo, hi = model.speed_range
    scale = float(np.max(np.abs(model.curve(np.array([lo, hi])))))
    span = hi - lo
    current = (-0.04 * span, 0.04 * span) if lo < 0 else (-0.04 * span, 0.0)
    return {"resistance_factor": (0.9, 1.1), "disturbance_force": (-0.01 * scale, 0.02 * scale),
            "current": current}


def worst_case_steady_pairs(model, unc: dict, n=1501):
    """Equilibria ``(y*, Y*)`` of the two worst-case lines (docs/uncertainty.md §3-§4)
    under a constant thrust: ``y*`` on a grid of the lower bound's valid range gives
    the thrust, and every ``Y*`` where the upper line balances it is found by bisection.
    """
    k_lo, k_hi = unc.get("resistance_factor", (1.0, 1.0))
    c_lo, c_hi = unc.get("current", (0.0, 0.0))
    d_lo, d_hi = unc.get("disturbance_force", (0.0, 0.0))
    lo, hi = model.speed_range
    table = model.table
    y = np.linspace(max(lo, lo + c_lo), hi + c_lo, n)
    x = blend.evaluate(table, y - c_lo, blend.LOWER)
    thrust = np.maximum(k_hi * x, k_lo * x) - d_lo

    def balance(big_y, f):  # upper net force at Y with thrust f; zero at equilibrium
        x = blend.evaluate(table, big_y - c_hi, blend.UPPER)
        return f - np.minimum(k_lo * x, k_hi * x) + d_hi

    grid_y = np.linspace(lo + c_hi, hi + c_hi, 4001)
    values = balance(grid_y[None, :], thrust[:, None])
    rows, cols = np.nonzero(np.sign(values[:, :-1]) * np.sign(values[:, 1:]) <= 0)
    a, b = grid_y[cols], grid_y[cols + 1]
    f = thrust[rows]
    for _ in range(60):
        mid = 0.5 * (a + b)
        left = balance(a, f) * balance(mid, f) <= 0
        a, b = np.where(left, a, mid), np.where(left, mid, b)
    return y[rows], 0.5 * (a + b)


@pytest.mark.parametrize("with_uncertainty", [False, True], ids=["alone", "uncertain"])
def test_band_above_bounds_every_steady_width(model, with_uncertainty):
    """docs/band.md §3 (a): every pair of steady bounds whose lower speed is >= u is at
    most band_above(u) apart; the band does not increase with u."""
    unc = zoo_uncertainty(model) if with_uncertainty else {}
    lo, hi = model.speed_range
    y_star, big_y_star = worst_case_steady_pairs(model, unc)
    inside = (y_star >= lo) & (y_star <= hi)
    width = big_y_star[inside] - y_star[inside]
    band = model.band_above(y_star[inside], unc)
    assert width.size > 500
    excess = width - band
    assert np.max(excess) <= 1e-9 * max(1.0, abs(lo), abs(hi)), float(np.max(excess))
    u = np.linspace(lo, hi, 301)
    assert np.all(np.diff(model.band_above(u, unc)) <= 0)


def test_band_above_is_at_most_g_over_s_and_the_global_band(model):
    """Without uncertainty band_above(u) <= g(u)/s(u): the largest gap R_hi - R_lo on
    [u, hi] over the larger of the two bounds' smallest slopes there (the issue's form),
    and so band_above(lo) <= a_priori_band."""
    lo, hi = model.speed_range
    assert model.band_above(lo) <= model.a_priori_band * (1 + 1e-12)
    for u in np.linspace(lo, hi, 7)[:-1]:
        v = grid(model, 20001)
        v = v[v >= u]
        r_lo, s_lo = blend.evaluate(model.table, v, blend.UPPER, slope=True)
        r_hi, s_hi = blend.evaluate(model.table, v, blend.LOWER, slope=True)
        s = max(s_lo.min(), s_hi.min())
        if s > 0:
            # the band's slopes carry a 0.1 % margin and its grid is a little denser
            assert model.band_above(u) <= np.max(r_hi - r_lo) / s * (1 + 3e-3)
        assert model.band_above(u) <= hi - u + 1e-12


def test_band_above_for_the_container_ship_is_tight_away_from_rest(container):
    """The issue's figures: band_above at 5, 8 and 12 m/s against the exact largest
    steady width above each speed, with and without the illustrative uncertainty of
    configs/container_ship_uncertain.yaml (and a disturbance force). pytest -s prints
    them."""
    cases = {
        "model alone": ({}, 0.06, 1.05),
        "k [0.85, 1.15], current [-0.5, 0]": (
            {"resistance_factor": (0.85, 1.15), "current": (-0.5, 0.0)}, 3.5, 1.2),
        "and d [-5e4, 5e4] N": ({"resistance_factor": (0.85, 1.15), "current": (-0.5, 0.0),
                                 "disturbance_force": (-5e4, 5e4)}, 4.0, 1.2),
    }
    assert container.a_priori_band > 14.0
    for name, (unc, largest, ratio) in cases.items():
        y_star, big_y_star = worst_case_steady_pairs(container, unc)
        for u in (5.0, 8.0, 12.0):
            band = container.band_above(u, unc)
            exact = np.max((big_y_star - y_star)[y_star >= u])
            print(f"{name}: band_above({u:g}) = {band:.4f} m/s, exact {exact:.4f} m/s")
            assert exact <= band <= ratio * exact
            assert band <= largest
    # the g(u)/s(u) alone would be three times wider at 5 m/s
    assert container.band_above(5.0) < 0.06 < 0.15


def _container_uncertainty():
    return Uncertainty(resistance_factor=(0.85, 1.15), current=(-0.5, 0.0),
                       disturbance_force=(-5e4, 5e4), mass=(2.13e7, 2.35e7),
                       wake_fraction=(0.15, 0.22), thrust_deduction=(0.15, 0.20))


@pytest.mark.parametrize("with_uncertainty", [False, True], ids=["alone", "uncertain"])
def test_band_above_bounds_simulated_steady_widths(container, with_uncertainty):
    """Constant thrust, a long horizon: the simulated width (less the integration
    margin on each side) of every valid scenario is at most band_above of the lowest
    speed its lower bound reached."""
    unc = _container_uncertainty() if with_uncertainty else Uncertainty()
    lo, hi = container.speed_range
    top = 0.85 * float(container.curve(hi)) - 6e4 if with_uncertainty else 0.98 * float(
        container.curve(hi))
    thrust = np.linspace(2e4 if not with_uncertainty else 2e5, top, 40)
    u0 = np.array([container.equilibrium_speed(f) for f in thrust])
    t = np.linspace(0.0, 4e4, 201)
    res = container.simulate(thrust, t, u0, uncertainty=unc)
    valid = res.valid.all(axis=1)
    assert valid.sum() >= 35
    raw = res.upper - res.lower - 2 * res.numerical_margin  # unwidened
    assert np.max(np.abs(raw[:, -1] - raw[:, -20])[valid]) < 1e-6  # steady
    width = raw[valid, -1]
    band = container.band_above(np.clip(res.lower.min(axis=1)[valid], lo, hi), unc)
    assert np.all(width <= band), float(np.max(width - band))
    assert np.max(width / band) > (0.98 if not with_uncertainty else 0.9)  # and tight


def test_band_above_holds_at_all_times_without_a_mass_interval(container):
    """docs/band.md §3 (b): without a mass interval, bounds that start together stay
    within band_above of the lowest lower speed so far, for a changing thrust too."""
    unc = Uncertainty(resistance_factor=(0.85, 1.15), current=(-0.5, 0.0),
                      disturbance_force=(-5e4, 5e4))
    lo, hi = container.speed_range
    rng = np.random.default_rng(11)
    t = np.linspace(0.0, 8000.0, 801)
    for _ in range(3):
        times = np.concatenate([[0.0], np.sort(rng.uniform(0.0, 6000.0, 7))])
        thrust = fs_programme(times, rng.uniform(2e5, 1.4e6, 8))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = container.simulate(thrust, t, rng.uniform(4.0, 12.0, 5), uncertainty=unc)
        lowest = np.clip(np.minimum.accumulate(res.lower, axis=1), lo, hi)
        width = res.upper - res.lower - 2 * res.numerical_margin
        excess = np.where(res.valid, width - container.band_above(lowest, unc), -np.inf)
        assert np.max(excess) <= 0.0, float(np.max(excess))


def fs_programme(times, values):
    from fuzzyship.programme import Programme

    return Programme(times, values)


def test_band_above_arguments(container, paper):
    assert isinstance(container.band_above(5.0), float)
    u = np.array([[5.0, 8.0], [12.0, 16.0]])
    band = container.band_above(u)
    assert band.shape == (2, 2)
    assert_allclose(band.ravel(), [container.band_above(x) for x in u.ravel()], rtol=0)
    # one rule, straight lines: exactly the rule's band, as a_priori_band
    assert paper.band_above(1.0) == pytest.approx(0.45, rel=1e-12)
    assert paper.band_above(2.5) == pytest.approx(0.45, rel=1e-12)
    with pytest.raises(DomainError, match="u = 18.0 m/s is outside"):
        container.band_above(18.0)
    with pytest.raises(ParameterError, match="no astern range"):
        container.band_above(0.2, {"current": (-0.5, 0.5)})
    # mass, wake fraction and thrust deduction do not change a steady thrust band
    same = {"mass": (2.0e7, 2.5e7), "wake_fraction": (0.1, 0.3), "thrust_deduction": (0.1, 0.3)}
    assert container.band_above(8.0, same) == container.band_above(8.0)
    # the default is the model's own uncertainty, as in simulate; {} is the model alone
    unc = {"resistance_factor": (0.9, 1.1)}
    carrying = dataclasses.replace(container, uncertainty=unc)
    assert carrying.band_above(8.0) == container.band_above(8.0, unc) > 10 * (
        carrying.band_above(8.0, {}))
    # per-scenario intervals: their hull
    per = Uncertainty(resistance_factor=(np.array([0.9, 1.0]), np.array([1.0, 1.1])))
    assert container.band_above(8.0, per) == container.band_above(8.0, unc)


# -- the nominal through R at the nodes (issue 12, item 4) -------------------------------


def _midline_table(model):
    """The model's blend with every rule's nominal replaced by its midline: the nominal
    before issue 12 (same nodes, same supporting lines)."""
    packed, it = [], iter(model.rules)
    for regime, nodes in zip(model.regimes, model.table.nodes, strict=True):
        rules = [next(it) for _ in range(1 if len(nodes) == 2 else len(nodes))]
        per_node = rules * 2 if len(nodes) == 2 else rules
        lines = [(r.slope, r.linearization.midline_intercept, r.upper_intercept,
                  r.lower_intercept) for r in per_node]
        packed.append((regime.membership, nodes, lines))
    t = model.table
    return blend.BlendTable.build(model.speed_range, packed, t.edge_slopes, t.kinks,
                                  t.max_slope)


def _steady(f, thrust, lo, hi):
    return optimize.brentq(lambda u: f(u) - thrust, lo, hi, xtol=1e-13, rtol=1e-15)


@pytest.mark.parametrize("config", ["container_ship.yaml", "cybership2.yaml",
                                    "holtrop_example.yaml", "container_ship_fitted.yaml"])
def test_nominal_steady_speed_is_at_least_as_close_as_the_midline(config):
    m = load_model(CONFIGS / config)
    lo, hi = m.speed_range
    mid = _midline_table(m)
    r_lo, r_hi = float(m.curve(lo)), float(m.curve(hi))
    errors_new, errors_mid = [], []
    for thrust in np.linspace(r_lo, r_hi, 401)[1:-1]:
        exact = _steady(lambda u: float(m.curve(u)), thrust, lo, hi)
        try:
            new = m.equilibrium_speed(float(thrust))
            old = _steady(lambda u: float(blend.evaluate(mid, u)), thrust, lo, hi)
        except (DomainError, ValueError):
            continue
        errors_new.append(abs(new - exact))
        errors_mid.append(abs(old - exact))
    assert len(errors_new) > 300
    worst_new, worst_mid = max(errors_new), max(errors_mid)
    print(f"{config}: max |nominal - exact| steady speed {worst_new:.3g} m/s "
          f"(midline {worst_mid:.3g} m/s); mean {np.mean(errors_new):.3g} "
          f"(midline {np.mean(errors_mid):.3g})")
    assert worst_new <= worst_mid
    assert np.mean(errors_new) <= np.mean(errors_mid)


def test_no_drift_with_the_engine_off(container):
    assert container.resistance(0.0) == 0.0
    assert container.equilibrium_speed(0.0) == 0.0
    assert container.derivative(0.0, 0.0, 0.0) == 0.0


# -- names, the coverage check and error keys (issue 12, item 7) ------------------------


def test_linearize_is_a_deprecated_alias_of_jacobian(container):
    with pytest.warns(DeprecationWarning, match="use SurgeModel.jacobian"):
        old = container.linearize(8.0, "lower_bound", dt=1.0)
    new = container.jacobian(8.0, "lower_bound", dt=1.0)
    assert (old.A, old.B, old.affine) == (new.A, new.B, new.affine)


def test_check_coverage_names_the_regimes_on_either_side():
    from fuzzyship.model import check_coverage

    regs = [Regime("slow", trap(0.0, 0.0, 2.0, 3.0)), Regime("fast", trap(4.0, 5.0, 10.0, 10.0))]
    with pytest.raises(ParameterError, match=r"'slow' \(regimes\[0\]\) ends at 3 kn; "
                                             r"'fast' \(regimes\[1\]\) starts at 4 kn") as err:
        check_coverage(regs, (0.0, 10.0), speed=lambda u: f"{u:g} kn")
    assert err.value.key == "regimes[0].membership"
    check_coverage(regs[:1] + [Regime("fast", trap(2.0, 5.0, 10.0, 10.0))], (0.0, 10.0))


@pytest.mark.parametrize("change, key", [
    (dict(mass=-1.0), "mass"),
    (dict(added_mass=-1.0), "added_mass"),
    (dict(curve="quadratic"), "curve"),
    (dict(tolerance=0.0), "tolerance"),
    (dict(tolerance=1e-9), "tolerance"),
    (dict(speed_range=(5.0, 1.0)), "speed_range"),
    (dict(regimes=[]), "regimes"),
    (dict(regimes=[Regime("a", trap(0, 0, 4, 6)), Regime("a", trap(4, 6, 10, 10))]),
     "regimes[1].name"),
    (dict(regimes=[Regime("a", trap(0, 0, 4, 6)), Regime("b", trap(4, 6, 12, 12))]),
     "regimes[1].membership"),
    (dict(regimes=[Regime("a", trap(0, 0, 3, 4)), Regime("b", trap(5, 6, 10, 10))]),
     "regimes[0].membership"),
    (dict(regimes=[Regime("a", trap(0, 0, 4, 6)),
                   Regime("b", trap(4, 6, 10, 10), (4.0, 10.0))]), "regimes[1].nodes"),
    (dict(propeller="big"), "propeller"),
    (dict(uncertainty={"mass": (1.0, 2.0, 3.0)}), "uncertainty"),
])
def test_validation_errors_carry_the_key_they_concern(change, key):
    kwargs = dict(mass=100.0, curve=PowerLaw(1.0, 2.0), speed_range=(0.0, 10.0),
                  tolerance=0.5,
                  regimes=[Regime("a", trap(0, 0, 4, 6)), Regime("b", trap(4, 6, 10, 10))])
    kwargs.update(change)
    with pytest.raises(ParameterError) as err:
        SurgeModel(**kwargs)
    assert err.value.key == key, str(err.value)


def test_values_at_one_speed_are_floats_like_step_and_derivative():
    model = load_model(CONFIGS / "container_ship.yaml")
    for value in (model.resistance(6.0), model.thrust_for_speed(6.0),
                  model.resistance_derivative(6.0), *model.resistance_bounds(6.0),
                  model.resistance(np.float32(6.0)), model.resistance(6)):
        assert type(value) is float
    assert model.thrust_for_speed(6.0) == float(model.thrust_for_speed(np.array([6.0]))[0])
    for value in (model.resistance(np.array(6.0)), model.thrust_for_speed([6.0, 7.0])):
        assert isinstance(value, np.ndarray)  # arrays in, arrays out


def test_a_long_step_that_leaves_the_range_reports_the_exit_not_a_failure(ship):
    """Past the exit the line is an extrapolation and the run ran out of steps there; the
    exit decides: the end crossed with 'clip', a DomainError with 'raise'."""
    lo, hi = ship.speed_range
    assert ship.step(16.0, 3e6, 1e6, on_exit="clip") == hi
    assert ship.step(5.0, -1e-3, 1e9, on_exit="clip") == lo
    assert_array_equal(ship.step(np.array([16.0, 5.0]), np.array([3e6, -1e-3]), 1e9,
                                 on_exit="clip"), [hi, lo])
    with pytest.raises(DomainError, match=r"the speed reached 17\.0 m/s at t = 18\.8"):
        ship.step(16.0, 3e6, 1e6)
    with pytest.warns(DomainWarning):
        assert ship.step(16.0, 3e6, 1e6, on_exit="warn") == hi


def test_step_takes_any_real_scalar_and_refuses_what_is_not_one(ship):
    import enum
    from fractions import Fraction

    class Line(str, enum.Enum):
        NOMINAL = "nominal"

    class Odd(str):  # its str() is itself: no endless re-conversion
        def __str__(self):
            return Odd(str.__str__(self))

    plain = ship.step(10.0, 1e5, 1.0)
    for u, thrust, dt, line in ((np.float32(10.0), 1e5, 1.0, "nominal"),
                                (10, np.int64(100_000), np.float32(1.0), np.str_("nominal")),
                                (Fraction(10), 1e5, 1, Line.NOMINAL),
                                (10.0, 1e5, 1.0, Odd("nominal"))):
        out = ship.step(u, thrust, dt, line)
        assert type(out) is float and out == plain
    # dt as check_positive takes it, on either path: any real scalar but a bool
    for u in (10.0, np.array([10.0])):
        with pytest.raises(ParameterError, match="dt must be a real number"):
            ship.step(u, 1e5, True)
        assert float(np.ravel(ship.step(u, 1e5, Fraction(1)))[0]) == plain
    for u in (10.0, np.array([10.0])):
        with pytest.raises(ParameterError, match=r"dt must be finite and > 0, got 1000"):
            ship.step(u, 1e5, 10**400)
    # an exit's warning points at the caller's line, whatever the scalars' types
    with pytest.warns(DomainWarning) as caught:
        ship.step(np.float32(16.0), 3e6, np.int64(100), on_exit="warn")
    assert caught[0].filename == __file__
    for bad, match in (([[1.0], [1.0, 2.0]], "u must be a real number or array"),
                       (10**400, r"finite floats, got u=10000000000000000000\.\.\.")):
        with pytest.raises(ParameterError, match=match):
            ship.step(bad, 9e5, 1.0)
    with pytest.raises(ParameterError, match="thrust=10000000000000000000..."):
        ship.step(10.0, 10**400, 1.0)
    with pytest.raises(ParameterError, match="too large for a float"):
        ship.step(np.array([10.0]), 10**400, 1.0)
    with pytest.raises(ParameterError, match="thrust must be finite, got a number too large"):
        ship.simulate(10**400, [0.0, 1.0], 10.0)


def test_step_and_simulate_refuse_bools_and_masked_entries_and_take_decimals(ship):
    import decimal

    plain = ship.step(10.0, 1e5, 1.0)
    out = ship.step(decimal.Decimal("10"), 1e5, 1.0)
    assert type(out) is float and out == plain
    for args, match in (((True, 1e5, 1.0), "u must be a real number, got the bool True"),
                        ((10.0, np.bool_(True), 1.0), "thrust must be a real number, got the bool"),
                        ((np.array([9.0, 10.0]) > 9.5, 1e5, 1.0), "u must be a real number or "
                                                                  "array of numbers"),
                        ((np.ma.array([9.0, 10.0], mask=[0, 1]), 1e5, 1.0),
                         r"u has 1 masked \(missing\) entries")):
        with pytest.raises(ParameterError, match=match):
            ship.step(*args)
    with pytest.raises(ParameterError, match="u0 must be a real number, got the bool True"):
        ship.simulate(1e5, [0.0, 1.0], True)
    with pytest.raises(ParameterError, match=r"thrust has 2 masked \(missing\) entries"):
        ship.simulate(np.ma.masked_greater(np.array([1e5, 2e5, 3e5]), 1.5e5), [0.0, 1.0, 2.0],
                      10.0)
    # a masked array with nothing masked is its values
    assert ship.step(np.ma.array([10.0]), 1e5, 1.0)[0] == plain


def test_a_model_that_has_stepped_pickles_and_copies(ship):
    """model.step keeps a compiled function on the model (no dispatch per call), which
    does not pickle: pickling and copying leave it out, and the copy steps the same."""
    import copy
    import pickle

    speed = ship.step(6.0, 1e5, 1.0)
    for other in (pickle.loads(pickle.dumps(ship)), copy.deepcopy(ship), copy.copy(ship)):
        assert other.step(6.0, 1e5, 1.0) == speed


def test_a_shaft_speed_step_runs_each_line_as_simulate_does():
    # a control engineer's review: model.step takes a thrust, and holding the step's
    # start thrust for a shaft-speed plant gave 7.68 against 7.56 m/s over 20 s
    ship = load_model(Path(__file__).parents[1] / "configs" / "container_ship.yaml")
    prop = ship.propeller
    n = 2.0  # 120 rpm
    one = ship.simulate(shaft_speed=n, t=[0.0, 20.0], u0=6.0)
    assert ship.step_shaft_speed(6.0, n, 20.0) == one.nominal[-1]
    # each bound from its own previous value, 40 steps: the exact ship stays inside
    speeds = np.array([6.0, 6.0, 6.0])
    lines = ["nominal", "lower_bound", "upper_bound"]
    exact = 6.0
    for _ in range(40):
        speeds = ship.step_shaft_speed(speeds, n, 20.0, line=lines)
        exact = solve_ivp(lambda t, y: [(float(prop.net_thrust(y[0], n))
                                         - float(ship.curve(y[0]))) / ship.total_mass],
                          (0.0, 20.0), [exact], method="DOP853", rtol=1e-11,
                          atol=1e-12).y[0, -1]
        assert speeds[1] - 1e-10 <= exact <= speeds[2] + 1e-10  # the reference's error
    assert speeds[2] - speeds[1] > 1e-3  # a band, not a point
    with pytest.raises(DomainError, match="step left the model's speed_range .* from u = "
                                          "0.5 m/s at shaft speed -2.0 rev/s"):
        ship.step_shaft_speed(0.5, -2.0, 100.0)
    assert ship.step_shaft_speed(0.5, -2.0, 100.0, on_exit="clip") == 0.0
    with pytest.warns(DomainWarning):
        ship.step_shaft_speed(0.5, -2.0, 100.0, on_exit="warn")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ship.step_shaft_speed(0.5, -2.0, 100.0, on_exit="clip")  # silent
    with pytest.raises(DomainError, match="n is in rev/s, not rpm"):
        ship.step_shaft_speed(6.0, 120.0, 1.0)


def test_a_scalar_shaft_speed_step_is_the_general_paths_to_the_bit(monkeypatch):
    """model.step_shaft_speed on plain numbers takes one compiled step where one covers
    dt (engine.one_shaft_step), else the compiled trajectory alone
    (engine.step_shaft_one): the same speed, to the bit, as the engine's general path
    (an array of one) and as simulate; exits, failures, bounds and bad input go the
    general path, which says why."""
    ship = load_model(Path(__file__).parents[1] / "configs" / "container_ship.yaml")
    prop = ship.propeller
    lo, hi = ship.speed_range
    data, index = ship.table.data, ship.table.index
    row = np.array(line_rows(ship)[0][0])
    params = np.array(prop.kernel_params)
    rng = np.random.default_rng(11)
    taken = handed_on = longer = 0
    for _ in range(300):
        u = float(rng.uniform(lo, hi))
        n = float(rng.uniform(-0.5, 1.0) * prop.max_shaft_speed)
        dt = float(ship.first_step * 10.0 ** rng.uniform(-3, 1.5))
        alone = engine.one_shaft_step(data, index, row, params, n, dt, ship.first_step,
                                      engine.RTOL, ship.atol, u, engine.no_user_force)
        whole = engine.step_shaft_one(data, index, row, params, n, dt,
                                      min(ship.first_step, dt), engine.RTOL, ship.atol,
                                      engine.MAX_STEPS, u, engine.no_user_force)
        try:
            general = ship.step_shaft_speed(np.array([u]), n, dt, on_exit="clip")[0]
        except ParameterError:
            continue
        with monkeypatch.context() as patch:
            if alone == alone or (whole[1:3] == (0, np.inf) and lo <= whole[0] <= hi):
                # a shortcut's case (one step, or the trajectory alone with no exit):
                # the general path must not run
                patch.setattr(SurgeModel, "_step_shaft_speed",
                              lambda *a: pytest.fail("the general path ran"))
                longer += alone != alone
            scalar = ship.step_shaft_speed(u, n, dt, on_exit="clip")
        assert np.float64(scalar).tobytes() == np.float64(general).tobytes(), (u, n, dt)
        if alone == alone:
            taken += 1
            assert scalar == min(max(alone, lo), hi)
            assert scalar == ship.simulate(shaft_speed=n, t=[0.0, dt], u0=u).nominal[-1]
        else:
            handed_on += 1
    assert taken > 50 and handed_on > 50 and longer > 50, (taken, handed_on, longer)
    # bounds keep their proved margin: the general path, not the one unproved step
    for name in ("lower_bound", "upper_bound"):
        assert ship.step_shaft_speed(6.0, 2.0, 0.5, name) == ship.step_shaft_speed(
            np.array([6.0]), 2.0, 0.5, name)[0]
    # bad input is refused by the general path, with its message
    with pytest.raises(DomainError, match="n is in rev/s, not rpm"):
        ship.step_shaft_speed(6.0, 120.0, 0.5)
    with pytest.raises(ParameterError, match="shaft_speed"):
        ship.step_shaft_speed(6.0, math.nan, 0.5)
    with pytest.raises(DomainError):
        ship.step_shaft_speed(hi + 1.0, 1.0, 0.5)
    with pytest.raises(ParameterError, match="dt"):
        ship.step_shaft_speed(6.0, 1.0, math.inf)
    with pytest.raises(ParameterError, match="no propeller"):
        load_model(Path(__file__).parents[1] / "configs" / "paper_example.yaml").step_shaft_speed(
            1.0, 1.0, 0.5, on_exit="bad")  # the missing propeller first, as before
    # a hostile review: within the rounding slack past an end the shortcut clipped
    # silently, where the general path reports the exit
    with pytest.raises(DomainError, match="step left the model's speed_range"):
        ship.step_shaft_speed(0.0, -0.5, 1e-10)
    # the general path's shaft-speed slack is the shortcut's too (a solver at its bound)
    n_top = prop.max_shaft_speed * (1.0 + 0.5e-7)
    assert ship.step_shaft_speed(6.0, n_top, 0.5) == ship.step_shaft_speed(
        np.array([6.0]), n_top, 0.5)[0]
    # and a model that has taken a shortcut step still pickles (process pools, dask)
    import pickle

    again = pickle.loads(pickle.dumps(ship))
    assert again.step_shaft_speed(6.0, 2.0, 0.5) == ship.step_shaft_speed(6.0, 2.0, 0.5)


def test_a_linearization_where_the_blend_dips_warns():
    # a control engineer's review: just past the rule node at 0.1 m/s the container
    # ship's nominal line decreases, and to_statesp(ship, 0.1001) had an unstable pole
    # without a word (docs/ts_model.md §6)
    import warnings

    from fuzzyship.errors import LinearizationWarning

    ship = load_model(Path(__file__).parents[1] / "configs" / "container_ship.yaml")
    slope = blend.evaluate(ship.table, 0.1001, blend.NOMINAL, slope=True)[1]
    assert slope < 0.0 < float(ship.curve(0.1001)) and ship.jacobian(8.0).A[0, 0] < 0
    with pytest.warns(LinearizationWarning, match=r"the nominal line of the blend "
                      r"decreases at u0 = 0\.1001 m/s \(dR/du = -1[0-9.]+ N s/m\).* unstable "
                      r"pole A = [0-9.e-]+ 1/s"):
        local = ship.jacobian(0.1001)
    assert local.A[0, 0] > 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("error", LinearizationWarning)
        for u0 in (0.099, 0.2, 5.0, 8.0, 16.9):
            ship.jacobian(u0)
