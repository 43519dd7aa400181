"""Tests of fuzzyship.simulate: trajectories with guaranteed bounds.

The guarantee under test (docs/ts_model.md §2, comparison principle): while both bounds
stay in the speed range, ``lower <= u_exact <= upper`` for any thrust ``T(t, u)``,
open loop or state feedback. ``u_exact`` is computed here, independently of
``simulate``, by ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-12) on ``model.curve``.
Its error is of the order of 1e-12 per unit speed, so the enclosure is asserted with a
slack of ``SLACK * max(1, |u|)`` = 100 times that, and nothing wider.
"""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from fuzzyship.config import load_model
from fuzzyship.curves import PolynomialResistance, PowerLaw, TabulatedResistance
from fuzzyship.errors import DomainError, DomainWarning, ParameterError
from fuzzyship.linearize import linearize
from fuzzyship.membership import Membership
from fuzzyship.model import Regime, SurgeModel
from fuzzyship.propulsion import Propeller, rpm_to_rev_per_s
from fuzzyship.simulate import SimulationResult, simulate

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
REF_RTOL = 1e-12
SLACK = 1e-10


def exact_speed(model, thrust, t, u0, piecewise=False):
    """Independent reference: ``m du/dt = thrust(t, u) - R(u)`` on ``model.curve``.

    ``thrust`` takes and returns plain floats. The curve is evaluated at ``u`` clipped to
    its domain: a stage of the integrator may poke past the end of a table when ``u0``
    sits on it, the true speed (kept in range by the programmes below) never does.
    ``piecewise`` restarts the integration at every time of ``t``: thrust sampled on
    ``t`` has a corner there, and integrating through corners costs accuracy (400 of
    them cost DOP853 ~1e-8 m/s, measured).
    """
    curve, m = model.curve, model.total_mass
    dlo, dhi = curve.domain
    scale = max(1.0, *(abs(x) for x in model.speed_range))

    def rhs(tt, y):
        u = min(max(y[0], dlo), dhi)
        return [(thrust(tt, y[0]) - float(curve(u))) / m]

    def solve(span, y0, t_eval):
        sol = solve_ivp(rhs, span, [y0], method="DOP853", t_eval=t_eval, rtol=REF_RTOL,
                        atol=1e-14 * scale)
        assert sol.status == 0, sol.message
        return sol.y[0]

    if not piecewise:
        return solve((t[0], t[-1]), u0, t)
    out = [u0]
    for a, b in zip(t[:-1], t[1:], strict=True):
        out.append(solve((a, b), out[-1], [b])[-1])
    return np.array(out)


def assert_encloses(res, exact, label=""):
    """``lower <= exact <= upper`` where ``res.valid``; also the nominal, which obeys
    ``R_lo <= R_nom <= R_hi`` and so lies between the bounds too."""
    valid = res.valid
    slack = SLACK * np.maximum(1.0, np.abs(exact))
    below = np.where(valid, res.lower - exact, -np.inf)
    above = np.where(valid, exact - res.upper, -np.inf)
    assert np.all(below <= slack), f"{label}: lower above exact by {np.max(below)!r} m/s"
    assert np.all(above <= slack), f"{label}: exact above upper by {np.max(above)!r} m/s"
    inside = (res.nominal >= res.lower - slack) & (res.nominal <= res.upper + slack)
    assert np.all(inside | ~valid), f"{label}: nominal outside its bounds"
    return int(valid.sum())


# -- random models and thrust programmes ------------------------------------------------


def trap(*p):
    return Membership("trapmf", p)


def random_curve(rng, kind, lo, hi):
    if kind == "power":
        return PowerLaw(10 ** rng.uniform(0, 3), rng.uniform(1.2, 3.5))
    if kind == "polynomial":
        return PolynomialResistance(tuple(10 ** rng.uniform(-1, 1.5, 3)))
    # PCHIP table on exactly [lo, hi]; random scaling of the increments makes humps
    # (nearly flat stretches) and inflections
    speed = np.unique(np.concatenate([[lo, hi], rng.uniform(lo, hi, 6)]))
    base = 10 ** rng.uniform(0, 2) * speed * np.abs(speed)
    steps = np.diff(base) * np.exp(rng.uniform(-2.5, 1.0, len(speed) - 1))
    force = np.concatenate([[0.0], np.cumsum(steps)])
    if lo < 0:
        force -= np.interp(0.0, speed, force)
    return TabulatedResistance(speed, force)


def random_model(seed):
    """A seeded random model: curve, range (some astern), 1-3 regimes, tolerance."""
    rng = np.random.default_rng(seed)
    kind = ("power", "table", "polynomial")[seed % 3]
    astern = seed in (1, 3, 5)  # a table, a power law and a polynomial astern
    hi = 10 ** rng.uniform(0, 1.2)
    lo = -hi * rng.uniform(0.2, 0.5) if astern else hi * rng.uniform(0.0, 0.3)
    curve = random_curve(rng, kind, lo, hi)
    k = int(rng.integers(1, 4))
    cuts = np.sort(rng.uniform(lo + 0.2 * (hi - lo), hi - 0.2 * (hi - lo), k - 1))
    half = 0.08 * (hi - lo)
    regimes = []
    for i in range(k):
        a, b = (lo, lo) if i == 0 else (cuts[i - 1] - half, cuts[i - 1] + half)
        c, d = (hi, hi) if i == k - 1 else (cuts[i] - half, cuts[i] + half)
        regimes.append(Regime(f"r{i}", trap(a, b, max(b, c), d)))
    tol = linearize(curve, lo, hi).speed_band * 10 ** rng.uniform(-1.2, 0.0)
    prop = Propeller(diameter=(float(curve(hi)) / 2000.0) ** 0.25, kt=(0.5, -0.4),
                     wake_fraction=0.2, thrust_deduction=0.15)
    return SurgeModel(mass=10 ** rng.uniform(0, 5), curve=curve, speed_range=(lo, hi),
                      tolerance=tol, regimes=regimes, propeller=prop, name=f"random-{seed}")


PROGRAMMES = ("constant", "samples", "time", "controller", "shaft_speed")


def programme(model, kind, t, n, rng):
    """``simulate`` keyword arguments and each scenario's plain-float ``T(t, u)``.

    Thrust stays between R(low) and R(high) of the range at its ends, so the exact
    speed cannot leave the range (a bound still may: that is reported, not checked).
    """
    lo, hi = model.speed_range
    curve = model.curve
    prop = model.propeller

    def speeds(size):
        return rng.uniform(lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo), size)

    if kind == "constant":
        values = curve(speeds(n))
        return {"thrust": values}, [lambda tt, u, v=v: float(v) for v in values]
    if kind == "samples":
        levels = curve(speeds((n, 3)))
        corners = np.sort(rng.uniform(t[0], t[-1], (n, 2)), axis=1)
        values = np.stack([np.interp(t, [t[0], *c], lv) for c, lv in
                           zip(corners, levels, strict=True)])
        return {"thrust": values}, [lambda tt, u, v=v: float(np.interp(tt, t, v))
                                    for v in values]
    if kind == "time":
        ua, ub = np.sort(speeds((2, n)), axis=0)
        base, amp = curve(ua), curve(ub) - curve(ua)
        omega = rng.uniform(1.0, 5.0, n) * 2 * np.pi / (t[-1] - t[0])

        def thrust(tt, u):
            return base + amp * (0.5 + 0.5 * np.sin(omega * tt))

        return {"thrust": thrust}, [lambda tt, u, i=i: float(thrust(tt, u)[i]) for i in range(n)]
    if kind == "controller":
        # saturated proportional speed controller: thrust falls as speed rises
        u_ref = speeds(n)
        t_min, t_max = np.sort(curve(speeds((2, n))), axis=0)
        t_min, t_max = np.minimum(t_min, curve(u_ref)), np.maximum(t_max, curve(u_ref))
        gain = 10 ** rng.uniform(0, 1, n) * (curve(hi) - curve(lo)) / (hi - lo)

        def thrust(tt, u):
            return np.clip(curve(u_ref) + gain * (u_ref - u), t_min, t_max)

        return {"thrust": thrust}, [
            lambda tt, u, i=i: float(np.clip(curve(u_ref[i]) + gain[i] * (u_ref[i] - u),
                                             t_min[i], t_max[i])) for i in range(n)]
    # propeller by shaft speed: steady at one target speed, then a ramp to another
    targets = speeds((n, 2))
    rev = prop.shaft_speed_for(targets, curve(targets))
    t_ramp = t[0] + np.array([0.3, 0.5]) * (t[-1] - t[0])
    shaft = np.stack([np.interp(t, t_ramp, r) for r in rev])  # [rev/s]
    return {"shaft_speed": shaft}, [
        lambda tt, u, r=r: float(prop.net_thrust(u, np.interp(tt, t, r))) for r in shaft]


def horizon(model, rng, n_t=60):
    tau = model.total_mass / float(np.median([r.slope for r in model.rules]))
    return np.linspace(0.0, tau * rng.uniform(2.0, 5.0), n_t)


@pytest.mark.parametrize("kind", PROGRAMMES)
@pytest.mark.parametrize("seed", range(8))
def test_enclosure_against_an_independent_reference(seed, kind):
    model = random_model(seed)
    rng = np.random.default_rng(1000 + seed)
    lo, hi = model.speed_range
    t = horizon(model, rng)
    n = 3
    u0 = np.array([lo, rng.uniform(lo, hi), hi])
    kwargs, per_scenario = programme(model, kind, t, n, rng)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DomainWarning)  # exits are allowed, not checked
        res = model.simulate(t=t, u0=u0, **kwargs)
    assert res.lower.shape == res.upper.shape == res.nominal.shape == (n, len(t))
    checked = 0
    for i in range(n):
        exact = exact_speed(model, per_scenario[i], t, u0[i],
                            piecewise=kind in ("samples", "shaft_speed"))
        one = SimulationResult(t, res.nominal[i], res.lower[i], res.upper[i], res.band, None,
                               (), res.numerical_margin[i], model)
        checked += assert_encloses(one, exact, f"{model.name} {kind} scenario {i}")
    assert checked >= len(t), "most of the run must be checked"


@pytest.mark.parametrize("seed", [0, 1, 2, 5])
def test_tight_enclosure_where_a_bound_touches_the_curve(seed):
    """Steady thrust at the speed where a blended bound comes closest to R: the bound
    and the exact speed then converge to (nearly) the same steady state."""
    model = random_model(seed)
    lo, hi = model.speed_range
    u = np.linspace(lo, hi, 4001)[20:-20]
    r = model.curve(u)
    r_lo, r_hi = model.resistance_bounds(u)
    targets = [u[np.argmin(r - r_lo)], u[np.argmin(r_hi - r)]]
    t = horizon(model, np.random.default_rng(seed), 80)
    for u_star in targets:
        thrust = float(model.curve(u_star))
        for u0 in (lo, hi):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DomainWarning)
                res = model.simulate(thrust, t, u0)
            exact = exact_speed(model, lambda tt, uu, T=thrust: T, t, u0)
            assert_encloses(res, exact, f"{model.name} u* = {u_star}")


def test_simulate_reference_agrees_with_the_independent_one():
    model = random_model(3)
    rng = np.random.default_rng(7)
    t = horizon(model, rng)
    kwargs, per = programme(model, "controller", t, 1, rng)
    f = kwargs["thrust"]
    res = model.simulate(lambda tt, u: float(f(tt, np.array([u]))[0]), t, 0.5 * sum(
        model.speed_range), reference=True)
    exact = exact_speed(model, per[0], t, 0.5 * sum(model.speed_range))
    assert_allclose(res.reference, exact, rtol=0, atol=1e-9 * max(1.0, np.max(np.abs(exact))))


def test_astern_with_negative_thrust():
    """CyberShip II backing down: thrust reversed from ahead to astern."""
    model = load_model(CONFIGS / "cybership2.yaml")
    t = np.linspace(0.0, 120.0, 241)
    ahead, astern = float(model.curve(0.6)), float(model.curve(-0.2))
    assert astern < 0
    thrust = np.where(t < 40.0, ahead, astern)
    res = model.simulate(thrust, t, 0.0, reference=True)
    assert res.ok and np.all(res.valid)
    exact = exact_speed(model, lambda tt, u: float(np.interp(tt, t, thrust)), t, 0.0,
                        piecewise=True)
    assert_encloses(res, exact, "cybership2 astern")
    assert res.lower[-1] < -0.15 and res.upper[-1] < -0.15  # going astern at the end
    assert np.any(res.nominal > 0.5)  # it was ahead before


def test_vectorised_runs_equal_scalar_runs():
    model = load_model(CONFIGS / "cybership2.yaml")
    lo, hi = model.speed_range
    t = np.linspace(0.0, 40.0, 81)
    u0 = np.array([-0.3, 0.0, 0.4, 1.0])
    n = len(u0)
    levels = model.curve(np.array([-0.2, 0.1, 0.5, 0.9]))
    samples = levels[:, None] * (1.0 + 0.3 * np.sin(t / 5.0))[None, :]
    for thrust in (levels, samples, samples[1:2]):
        res = model.simulate(thrust, t, u0)
        assert res.nominal.shape == res.lower.shape == res.upper.shape == (n, len(t))
        assert res.numerical_margin.shape == (n, len(t))
        for i in range(n):
            one = thrust[i] if thrust.ndim == 1 else thrust[min(i, len(thrust) - 1)]
            single = model.simulate(float(one) if one.ndim == 0 else one, t, float(u0[i]))
            assert single.nominal.shape == (len(t),)
            for name in ("nominal", "lower", "upper"):
                assert_allclose(getattr(res, name)[i], getattr(single, name), rtol=0,
                                atol=1e-12, err_msg=f"{name} scenario {i} thrust {thrust.shape}")


def test_vectorised_feedback_matches_scalar_runs_to_integration_accuracy():
    """A callable sees all scenarios at one time, so they share steps: agreement is to
    the integrator's tolerance, not to the last bit."""
    model = load_model(CONFIGS / "container_ship.yaml")
    t = np.linspace(0.0, 1500.0, 61)
    u0 = np.array([0.0, 8.0, 15.0])
    res = model.simulate(shaft_speed=2.0, t=t, u0=u0)  # 120 rpm
    for i, start in enumerate(u0):
        single = model.simulate(shaft_speed=2.0, t=t, u0=float(start))
        assert_allclose(res.nominal[i], single.nominal, rtol=1e-8, atol=1e-8)
        assert_allclose(res.lower[i], single.lower, rtol=1e-8, atol=1e-8)


@pytest.mark.parametrize("n_t", [2, 11, 50, 400])
def test_margin_covers_the_error_at_every_output_time(n_t):
    """Linear R (found by tests/test_properties.py): the band is 0, so lower = upper =
    exact up to integration error, and only the margin keeps the enclosure. Outputs
    interpolated inside a step once had errors up to 100x the step's embedded estimate.
    """
    model = SurgeModel(mass=1.0, curve=PolynomialResistance((0.1,)), speed_range=(-0.5, 1.0),
                       tolerance=0.015, regimes=[Regime("astern", Membership("gaussmf", (
                           -0.5, 1.5))), Regime("ahead", Membership("gaussmf", (1.0, 1.5)))])
    assert model.worst_band == 0.0

    def thrust(tt, u):
        return -0.05 + 0.15 * (0.5 + 0.5 * math.sin(0.2 * math.pi * tt))

    t = np.linspace(0.0, 10.0, n_t)
    res = model.simulate(thrust, t, -0.5)
    assert_encloses(res, exact_speed(model, thrust, t, -0.5), f"{n_t} outputs")


# -- domain exits ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def paper():
    return load_model(CONFIGS / "paper_example.yaml")


def test_leaving_the_range_is_reported(paper):
    t = np.linspace(0.0, 1.0, 21)
    with pytest.warns(DomainWarning, match=r"upper speed of scenario 0 left the speed range"):
        res = paper.simulate(20.0, t, 3.9)  # R(4) = 16 < 20: the ship speeds out of [1, 4]
    assert not res.ok
    upper = [e for e in res.exits if e.trajectory == "upper"]
    assert upper and upper[0].time > 0 and upper[0].speed == 4.0  # the top it crossed
    k = int(np.searchsorted(t, upper[0].time))
    assert res.upper[k] > 4.0 and not res.valid[k:].any() and res.valid[:k].all()
    # nothing is extrapolated: every line is held at the top it crossed (the bounds
    # widened by their margin), as SurgeModel.step(..., on_exit="warn") does
    nominal = [e for e in res.exits if e.trajectory == "nominal"][0]
    after = t > nominal.time
    assert np.all(res.nominal[after] == 4.0)
    assert_allclose(res.upper[t > upper[0].time], 4.0, atol=1e-6)
    with pytest.raises(DomainError, match=r"left the speed range at t = .* are not bounded"):
        paper.simulate(20.0, t, 3.9, on_exit="raise")


def test_leaving_through_the_bottom_and_vectorised_exit_indices(paper):
    t = np.linspace(0.0, 2.0, 41)
    with pytest.warns(DomainWarning, match="lower speed of scenario 1"):
        res = paper.simulate(np.array([9.0, 0.5]), t, np.array([3.0, 1.5]))
    assert {(e.scenario, e.trajectory) for e in res.exits} >= {(1, "lower")}
    assert res.valid[0].all() and not res.valid[1, -1]
    assert all(e.scenario == 1 for e in res.exits)


def test_no_warning_inside_the_range(paper):
    t = np.linspace(0.0, 2.0, 41)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DomainWarning)
        res = paper.simulate(9.0, t, 3.0, on_exit="raise")
    assert res.ok and res.exits == () and res.valid.all()


# -- the a-priori band and the nominal error -------------------------------------------------


@pytest.mark.parametrize("seed", range(6))
def test_a_priori_band_bounds_the_width_for_open_loop_thrust(seed):
    model = random_model(seed)
    if not math.isfinite(model.a_priori_band):
        pytest.skip("contraction rate <= 0: no finite a-priori band")
    rng = np.random.default_rng(seed)
    t = horizon(model, rng)
    lo, hi = model.speed_range
    for kind in ("constant", "samples", "time"):
        kwargs, _ = programme(model, kind, t, 3, rng)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DomainWarning)
            res = model.simulate(t=t, u0=np.linspace(lo, hi, 3), **kwargs)
        # the bounds are widened by the integration margin on each side
        width = res.width - 2 * res.numerical_margin
        excess = np.where(res.valid, width - res.band, -np.inf)
        assert np.max(excess) <= 1e-9 * max(1.0, abs(lo), abs(hi)), (kind, np.max(excess))


def test_one_rule_bounds_are_the_closed_form_linear_solutions(paper):
    """One rule: the bounds solve y' + 5y = t^2 + 1 + 4 (secant, 2.3) and
    Y' + 5Y = t^2 + 1 + 6.25 (tangent, 2.4) from 4, in closed form (1.12)-(1.15); their
    gap is the band (1.17). The margin must cover the integration error of each bound."""
    t = np.linspace(0.0, 1.0, 101)
    res = paper.simulate(lambda tt, u: tt**2 + 1, t, 4.0)

    def linear(c):  # y' + 5 y = t^2 + 1 - c, y(0) = 4
        def particular(tt):
            return tt**2 / 5 - 2 * tt / 25 + 2 / 125 + (1 - c) / 5

        return particular(t) + (4.0 - particular(0.0)) * np.exp(-5.0 * t)

    secant, tangent = linear(-4.0), linear(-6.25)
    assert_allclose(tangent - secant, res.band, rtol=0, atol=1e-14)
    assert_allclose(res.band, 0.45 * -np.expm1(-5.0 * t), rtol=1e-14)
    assert np.all(res.lower <= secant) and np.all(tangent <= res.upper)
    assert np.all(secant - res.lower <= 2 * res.numerical_margin)
    assert np.all(res.upper - tangent <= 2 * res.numerical_margin)


NOMINAL_ERROR_CASES = {
    # config, thrust or shaft-speed programme, t, u0
    "container_ship": ({"shaft_speed": lambda tt: np.interp(
                            tt, [0, 100, 160], rpm_to_rev_per_s([70.0, 70.0, 160.0]))},
                       np.linspace(0.0, 1500.0, 301), 7.3),
    "cybership2": ({"thrust": "steps"}, np.linspace(0.0, 120.0, 241), 0.0),
    "paper_example": ({"thrust": lambda tt, u: tt**2 + 1}, np.linspace(0.0, 3.0, 301), 4.0),
}


@pytest.mark.parametrize("name", sorted(NOMINAL_ERROR_CASES))
def test_nominal_error_is_reported_and_within_the_width(name):
    model = load_model(CONFIGS / f"{name}.yaml")
    kwargs, t, u0 = NOMINAL_ERROR_CASES[name]
    if kwargs.get("thrust") == "steps":  # ahead, harder ahead, then astern
        ahead, full, astern = (float(model.curve(u)) for u in (0.4, 0.9, -0.2))
        kwargs = {"thrust": np.select([t < 30, t < 70], [ahead, full], astern)}
    res = model.simulate(t=t, u0=u0, reference=True, **kwargs)
    assert res.ok
    err = np.abs(res.nominal_error)
    k = int(np.argmax(err))
    print(f"\n{name}: max |nominal - reference| = {err[k]:.3e} m/s at t = {t[k]:.4g} s "
          f"(width there {res.width[k]:.3e}, max width {np.max(res.width):.3e}, "
          f"tolerance {model.tolerance:g}, worst rule band {model.worst_band:.3e} m/s)")
    # nominal and exact speed both lie in [lower, upper], so they differ by <= the width
    assert np.all(err <= res.width + SLACK * np.maximum(1.0, np.abs(res.reference)))
    assert err[k] < model.tolerance


def test_reference_reproduces_the_papers_exact_solution(paper):
    """Eq. (2.9): yd = t + 4 exp(-t^2) / (1 + 2 sqrt(pi) erf(t)) for (2.1), y(0) = 4."""
    from scipy.special import erf

    t = np.linspace(0.0, 3.0, 31)
    exact = t + 4 * np.exp(-t**2) / (1 + 2 * np.sqrt(np.pi) * erf(t))
    assert_allclose(exact_speed(paper, lambda tt, u: tt**2 + 1, t, 4.0), exact, rtol=0,
                    atol=1e-10)
    res = paper.simulate(lambda tt, u: tt**2 + 1, t, 4.0, reference=True)
    assert_allclose(res.reference, exact, rtol=0, atol=1e-9)
    assert np.all(res.lower <= exact) and np.all(exact <= res.upper)


# -- bad input ----------------------------------------------------------------------------------


@pytest.mark.parametrize("kwargs, error, match", [
    ({"thrust": 9.0, "t": [0.0, 1.0, 1.0], "u0": 2.0}, ParameterError,
     r"t must be strictly increasing, but t\[2\] = 1\.0 follows t\[1\] = 1\.0"),
    ({"thrust": 9.0, "t": [0.0, 2.0, 1.0], "u0": 2.0}, ParameterError, "strictly increasing"),
    ({"thrust": 9.0, "t": [0.0], "u0": 2.0}, ParameterError, "at least 2 times"),
    ({"thrust": 9.0, "t": None, "u0": 2.0}, ParameterError, "t is required"),
    ({"thrust": 9.0, "t": [0.0, math.nan], "u0": 2.0}, ParameterError, "t must be finite"),
    ({"thrust": 9.0, "t": [0.0, 1.0], "u0": 4.5}, DomainError,
     r"u0 = 4\.5 m/s is outside the model's speed_range \[1\.0, 4\.0\]"),
    ({"thrust": 9.0, "t": [0.0, 1.0], "u0": [2.0, 0.5]}, DomainError, r"u0 = 0\.5 m/s"),
    ({"thrust": 9.0, "t": [0.0, 1.0], "u0": None}, ParameterError, "u0 is required"),
    ({"thrust": None, "t": [0.0, 1.0], "u0": 2.0}, ParameterError, "give thrust"),
    ({"thrust": lambda t, u: math.nan, "t": [0.0, 1.0], "u0": 2.0}, ParameterError,
     "thrust callable returned a non-finite value at t = 0.0 s"),
    ({"thrust": lambda t, u: np.ones(3), "t": [0.0, 1.0], "u0": 2.0}, ParameterError,
     r"thrust callable returned shape \(3,\)"),
    ({"thrust": lambda t, u: np.ones(3), "t": [0.0, 1.0], "u0": [2.0, 3.0]}, ParameterError,
     r"thrust callable returned shape \(3,\) at t = 0\.0 s; expected a number or shape \(2,\)"),
    ({"thrust": [1.0, 2.0, 3.0], "t": [0.0, 1.0], "u0": 2.0}, ParameterError,
     r"thrust for a scalar u0 must be a number or have shape \(2,\)"),
    ({"thrust": np.ones((3, 2)), "t": [0.0, 1.0], "u0": [2.0, 3.0]}, ParameterError,
     r"thrust for u0 of shape \(2,\) must be"),
    ({"thrust": math.inf, "t": [0.0, 1.0], "u0": 2.0}, ParameterError, "thrust must be finite"),
    ({"thrust": 9.0, "shaft_speed": 1.0, "t": [0.0, 1.0], "u0": 2.0}, ParameterError,
     r"give either thrust \[N\] or shaft_speed \[rev/s\], not both"),
    ({"shaft_speed": 1.0, "t": [0.0, 1.0], "u0": 2.0}, ParameterError,
     r"has no propeller, so it cannot take a shaft speed"),
    ({"thrust": 9.0, "t": [0.0, 1.0], "u0": 2.0, "on_exit": "ignore"}, ParameterError,
     r"on_exit must be one of \('warn', 'clip', 'raise'\), got 'ignore'"),
    ({"thrust": 9.0, "t": [0.0, 1.0], "u0": [[2.0]]}, ParameterError,
     "u0 must be a number or a 1-D array"),
])
def test_bad_input(paper, kwargs, error, match):
    with pytest.raises(error, match=match):
        simulate(paper, **kwargs)


def test_nominal_error_needs_the_reference(paper):
    res = paper.simulate(9.0, [0.0, 1.0], 2.0)
    with pytest.raises(ParameterError, match="reference=True"):
        res.nominal_error  # noqa: B018


def test_a_reference_that_cannot_finish_says_so(paper, monkeypatch):
    # a new user's review: a power law of exponent 0.1 (infinite slope at rest) made the
    # reference of a stop manoeuvre take tiny steps for ever, and `fuzzyship simulate`
    # hung; the reference now has a budget of right-hand sides (cut here to be quick)
    import fuzzyship.simulate as sim
    from fuzzyship.errors import ReferenceFailure

    monkeypatch.setattr(sim, "REFERENCE_CALLS", 50)
    monkeypatch.setattr(sim, "REFERENCE_CALLS_PER_OUTPUT", 0)
    t = np.linspace(0.0, 10.0, 11)
    with pytest.raises(ReferenceFailure, match=r"did not finish: 50 evaluations took it "
                       r"only to t = .* s of \[0, 10\] s.*the thrust \(thrust\) or R.*"
                       r"without reference=True") as info:
        paper.simulate(9.0, t, 2.0, reference=True)
    assert "reference=True" not in info.value.reason  # for callers that say their own
    # the budget grows with the outputs: 10 more per output time is enough here
    monkeypatch.setattr(sim, "REFERENCE_CALLS_PER_OUTPUT", 100)
    assert paper.simulate(9.0, t, 2.0, reference=True).reference.shape == t.shape
    monkeypatch.setattr(sim, "REFERENCE_CALLS_PER_OUTPUT", 0)
    assert paper.simulate(9.0, t, 2.0).reference is None  # the bounds do not need it
    monkeypatch.setattr(sim, "REFERENCE_CALLS", 10_000)
    assert paper.simulate(9.0, t, 2.0, reference=True).reference.shape == t.shape


def test_thrust_callable_sees_floats_for_a_scalar_run_and_arrays_for_a_batch(paper):
    seen = []

    def thrust(tt, u):
        seen.append(np.shape(u))
        return 9.0 + 0.0 * u

    paper.simulate(thrust, [0.0, 0.5], 2.0)
    assert set(seen) == {()}
    seen.clear()
    paper.simulate(thrust, [0.0, 0.5], np.array([2.0, 3.0]))
    assert set(seen) == {(2,)}


def test_table_ship_reference_from_rest_and_through_a_step_down():
    """Found in review: the exact reference of a table ship failed when it started at
    the table's end (its range event fired at t = 0) and when solver trial stages
    stepped past the table on a thrust step-down."""
    from fuzzyship import Membership, PowerLaw, Regime, SurgeModel, TabulatedResistance

    speed = np.array([0.0, 2.5, 5.0, 7.5, 10.0, 12.86])
    table = TabulatedResistance(speed, PowerLaw(1200.0, 2.1)(speed))
    model = SurgeModel(mass=1.2e5, curve=table, speed_range=(0.0, 12.86), tolerance=0.1,
                       regimes=[Regime("slow", Membership("trapmf", (0, 0, 4, 6))),
                                Regime("fast", Membership("trapmf", (4, 6, 12.86, 12.86)))])
    t = np.linspace(0.0, 300.0, 301)
    thrust = np.where(t < 150.0, float(table(10.8)), float(table(3.9)))
    res = model.simulate(thrust, t, 0.0, reference=True)
    assert res.ok and np.all(np.isfinite(res.reference))
    assert np.all(res.lower <= res.reference + 1e-9) and np.all(res.reference <= res.upper + 1e-9)
    assert abs(res.reference[149] - 10.8) < 0.05 and abs(res.reference[-1] - 3.9) < 0.1


def test_sliding_on_a_jump_of_the_lines_names_the_jump():
    # a hostile review: a tuned model with a zero-width ramp made its lines jump, and a
    # constant thrust between the two sides was called "a discontinuous (bang-bang) law"
    import dataclasses

    ship = load_model(Path(__file__).resolve().parents[1] / "configs" / "container_ship.yaml")
    crisp = dataclasses.replace(ship, regimes=[
        Regime("manoeuvring", Membership("trapmf", (0.0, 0.0, 8.0, 8.0))),
        Regime("sea", Membership("trapmf", (5.482, 5.482, 17.0, 17.0)))])
    with pytest.raises(ParameterError, match=r"slides along u = 8 m/s .* the lower_bound "
                       r"resistance line jumps there by 2530 N .* ramps of some width"):
        crisp.simulate(428e3, np.linspace(0.0, 3000.0, 601), 7.0)
    # under a current the jump is at 8 m/s through the water (a maintainer's review: the
    # ground speed was looked at, and the steps' limit said "check the mass")
    with pytest.raises(ParameterError, match=r"slides along u = 7.7 m/s .* jumps there by "
                       r"2530 N"):
        crisp.simulate(428e3, np.linspace(0.0, 3000.0, 601), 7.0, current=-0.3)
    # and model.step, for one speed or many, and under a current (a maintainer's review:
    # they still said "did not finish (chattering); check the mass and the thrust")
    for u, kwargs in ((7.0, {}), (np.array([7.0, 7.0]), {}), (7.0, {"current": -0.3})):
        with pytest.raises(ParameterError, match=r"did not finish: the lower_bound "
                           r"resistance line jumps by 2530 N at u = 8 m/s"):
            crisp.step(u, 428e3, 3000.0, line="lower_bound", **kwargs)
    # a steep continuous line near R = 0 is no jump: a bang-bang law is named as one
    steep = SurgeModel(mass=1e4, curve=PolynomialResistance([2e4, 50.0]),
                       speed_range=(-2.0, 2.0), tolerance=0.05,
                       regimes=[Regime("all", Membership("trapmf", (-2.0, -2.0, 2.0, 2.0)))])
    with pytest.raises(ParameterError, match=r"chatters: it jumps at u = .* the net force "
                       r"T - R switches sign .* discontinuous \(bang-bang\) law"):
        steep.simulate(lambda t, u: -5e3 * np.sign(u), np.linspace(0.0, 100.0, 11), 1.0)


@pytest.mark.parametrize("u0", [5.0, np.array([5.0, 6.0])], ids=["scalar", "batch"])
def test_a_bang_bang_law_with_a_weak_side_stops_where_it_starts_to_slide(u0):
    # np.where(u < 10, 1.5e6, 6.6e5) N brakes the container ship by 3 kN above 10 m/s:
    # steps grew long on that side and reset the kernel's count of sign flips, so the
    # run went on to its step budget (18.5 s, stopped at t = 137.9 s) before the slide
    # was named; counted in time, it stops where the speed first reaches 10 m/s
    from fuzzyship.config import load_model

    ship = load_model(Path(__file__).parents[1] / "configs" / "container_ship.yaml")
    t = np.linspace(0.0, 600.0, 6001)
    reach = ship.simulate(1.5e6, t, 5.0).nominal
    first = float(t[np.argmax(reach >= 10.0)])  # 102.4 s
    with pytest.raises(ParameterError, match=r"chatters: it jumps at u = 10 m/s \(at t = "
                       r"([0-9.]+) s") as info:
        ship.simulate(lambda tt, u: np.where(u < 10.0, 1.5e6, 6.6e5), t[::10], u0)
    stopped = float(re.search(r"at t = ([0-9.]+) s", str(info.value)).group(1))
    assert first - 0.1 <= stopped <= first + 1.0, (stopped, first)


def test_a_slide_the_step_count_ran_into_is_named_as_chattering():
    # a control engineer's review: np.where(u < 10, 1.5e6, 6.6e5) N on the container ship
    # (braking only 3 kN above 10 m/s) ran out of steps and was called too fast
    # dynamics; at the stop, a jump of the net force across the speed is a bang-bang
    # slide, a steep smooth law is not (its change shrinks as the speeds close in)
    from fuzzyship.config import load_model
    from fuzzyship.programme import as_drive
    from fuzzyship.simulate import _switches_across

    ship = load_model(Path(__file__).parents[1] / "configs" / "container_ship.yaml")
    t = np.linspace(0.0, 600.0, 601)
    r10 = float(ship.curve(10.0))
    bang_bang = as_drive(ship, lambda tt, u: np.where(u < 10.0, 1.5e6, 6.6e5), None, t, None)
    steep = as_drive(ship, lambda tt, u: r10 + 2e9 * (10.0 - u), None, t, None)
    mild = as_drive(ship, lambda tt, u: r10 + 2e5 * (10.0 - u), None, t, None)
    assert _switches_across(ship, bang_bang, 215.4, 10.0000009)  # where the run stopped
    assert not _switches_across(ship, steep, 215.4, 10.0)
    assert not _switches_across(ship, mild, 215.4, 10.0)
    assert not _switches_across(ship, as_drive(ship, 5e5, None, t, None), 215.4, 10.0)
