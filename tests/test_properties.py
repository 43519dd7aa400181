"""Property tests (hypothesis) of the Takagi-Sugeno surge model and its bounds.

Random curves (power laws with exponents 1.2-3.5, PCHIP tables with humps and
inflections, odd polynomials; a third of the ranges astern, across zero), random
overlapping memberships (``trapmf``/``trimf`` chains without gaps, ``gaussmf``),
random tolerances and random thrust programmes, including state feedback. The
properties are the guarantees of method.md, Sect. 4: normalised weights sum to one,
every weight vanishes outside its rule's interval, the blended lines enclose R(u), and
the simulated bounds enclose an independent ``solve_ivp`` solution wherever
``result.valid``; nothing is NaN.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from fuzzyship.curves import PolynomialResistance, PowerLaw, TabulatedResistance
from fuzzyship.errors import DomainWarning, ParameterError
from fuzzyship.linearize import linearize
from fuzzyship.membership import Membership
from fuzzyship.model import Regime, SurgeModel
from fuzzyship.propulsion import Propeller

SETTINGS = settings(deadline=None, max_examples=30, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
REF_RTOL = 1e-12
SLACK = 1e-10  # [per max(1, |u|)]: 100 times the reference's tolerance

unit = st.floats(0.0, 1.0)


@st.composite
def ranges(draw):
    hi = 10 ** draw(st.floats(-0.5, 1.3))
    if draw(st.integers(0, 2)) == 0:  # astern: the range crosses zero
        return -hi * draw(st.floats(0.1, 0.6)), hi
    return hi * draw(st.floats(0.0, 0.4)), hi


@st.composite
def curves(draw, lo, hi):
    kind = draw(st.sampled_from(["power", "table", "polynomial"]))
    if kind == "power":
        return PowerLaw(10 ** draw(st.floats(-1, 4)), draw(st.floats(1.2, 3.5)))
    if kind == "polynomial":
        c = draw(st.lists(st.floats(0.0, 50.0), min_size=1, max_size=4))
        c[draw(st.integers(0, len(c) - 1))] += 0.1  # at least one term > 0
        return PolynomialResistance(tuple(c))
    # a table on [lo, hi] whose increments are those of u|u| scaled by factors in
    # [e^-3, e]: small factors make humps (flat stretches), mixed ones inflections
    inner = draw(st.lists(st.floats(0.02, 0.98), min_size=2, max_size=9, unique=True))
    speed = np.unique(np.concatenate([[lo, hi], lo + (hi - lo) * np.array(inner)]))
    base = speed * np.abs(speed)
    factors = np.exp(draw(st.lists(st.floats(-3.0, 1.0), min_size=len(speed) - 1,
                                   max_size=len(speed) - 1)))
    force = np.concatenate([[0.0], np.cumsum(np.diff(base) * factors)])
    if lo < 0:
        force = force - np.interp(0.0, speed, force)
    return TabulatedResistance(speed, 10 ** draw(st.floats(0, 3)) * force)


@st.composite
def memberships(draw, lo, hi):
    """Regimes that cover [lo, hi] without a gap."""
    w = hi - lo
    k = draw(st.integers(1, 4))
    if draw(st.integers(0, 4)) == 0:  # Gaussians: positive everywhere
        k = max(k, 2)
        sigma = draw(st.floats(0.6, 1.5)) * w / (k - 1)
        return [Membership("gaussmf", (lo + w * i / (k - 1), sigma)) for i in range(k)]
    cuts = sorted(draw(st.lists(st.floats(0.15, 0.85), min_size=k - 1, max_size=k - 1,
                                unique=True)))
    cuts = [lo + w * c for c in cuts]
    edges = [lo, *cuts, hi]
    ramps = []
    for i, x in enumerate(cuts):
        room = 0.45 * min(x - edges[i], edges[i + 2] - x)
        if room <= 1e-6 * w:
            return [Membership("trapmf", (lo, lo, hi, hi))]
        v = sorted(x + room * np.array(draw(st.lists(st.floats(-1, 1), min_size=4,
                                                     max_size=4, unique=True))))
        if np.min(np.diff(v)) < 0.02 * room:  # keep overlaps clear of round-off
            v = list(x + room * np.array([-0.9, -0.3, 0.3, 0.9]))
        # falling ramp of the left regime and rising ramp of the right one overlap
        fall, rise = draw(st.sampled_from([((v[0], v[2]), (v[1], v[3])),
                                           ((v[1], v[3]), (v[0], v[2])),
                                           ((v[0], v[3]), (v[1], v[2])),
                                           ((v[1], v[2]), (v[0], v[3]))]))
        ramps.append((fall, rise))
    out = []
    for i in range(k):
        a, b = (lo, lo) if i == 0 else ramps[i - 1][1]
        c, d = (hi, hi) if i == k - 1 else ramps[i][0]
        if 0 < i < k - 1 and draw(st.booleans()) and b < c:
            out.append(Membership("trimf", (a, 0.5 * (b + c), d)))
        else:
            out.append(Membership("trapmf", (a, b, c, d)))
    if draw(st.booleans()):
        out.append(Membership("gaussmf", (lo + w * draw(unit), w * draw(st.floats(0.05, 0.5)))))
    return out


@st.composite
def models(draw):
    lo, hi = draw(ranges())
    curve = draw(curves(lo, hi))
    mfs = draw(memberships(lo, hi))
    whole = linearize(curve, lo, hi).speed_band  # 0 for a linear R: one exact rule
    tol = (whole or 0.01 * (hi - lo)) * 10 ** draw(st.floats(-1.3, 0.3))
    r_hi = float(curve(hi))
    prop = Propeller((r_hi / 2000.0) ** 0.25, (0.5, -draw(st.floats(0.1, 0.6))),
                     wake_fraction=0.2, thrust_deduction=0.15)
    try:
        return SurgeModel(mass=10 ** draw(st.floats(0, 6)), curve=curve, speed_range=(lo, hi),
                          tolerance=tol, regimes=[Regime(f"r{i}", mf) for i, mf in
                                                  enumerate(mfs)], propeller=prop)
    except ParameterError as exc:  # refused clearly, e.g. unsorted automatic nodes
        assert "not increasing" in str(exc), str(exc)
        assume(False)  # reject this example


def speed_grid(model, n=3001):
    lo, hi = model.speed_range
    pts = [np.linspace(lo, hi, n)]
    for r in model.regimes:
        pts += [np.asarray(model.regime_nodes(r.name)),
                np.asarray(r.membership.breakpoints, dtype=float)]
    return np.unique(np.clip(np.concatenate(pts), lo, hi))


@SETTINGS
@given(models())
def test_weights_sum_to_one_and_vanish_outside_their_intervals(model):
    u = speed_grid(model)
    for w in (model.rule_weights(u), model.regime_weights(u)):
        assert not np.isnan(w).any()
        assert np.all(w >= 0)
        assert np.max(np.abs(w.sum(axis=0) - 1.0)) <= 1e-12
    for r in model.rules:
        a, b = r.interval
        assert np.all(r.weight(u[(u < a) | (u > b)]) == 0.0)
        assert r.speed_band <= model.tolerance * (1 + 1e-9)


@SETTINGS
@given(models())
def test_blended_lines_enclose_the_curve(model):
    u = speed_grid(model, 10001)
    r = model.curve(u)
    lower, upper = model.resistance_bounds(u)
    nominal = model.resistance(u)
    assert not (np.isnan(lower).any() or np.isnan(upper).any() or np.isnan(nominal).any())
    tol = 1e-12 * float(np.max(np.abs(r)))
    assert np.all(lower <= r + tol) and np.all(r <= upper + tol)
    assert np.all((lower <= nominal + tol) & (nominal <= upper + tol))
    assert np.all(np.isfinite(model.resistance_derivative(u)))


@st.composite
def scenarios(draw):
    """A model, times, two start speeds, and a thrust programme for ``simulate``."""
    model = draw(models())
    lo, hi = model.speed_range
    curve = model.curve
    w = hi - lo
    tau = model.total_mass / float(np.median([r.slope for r in model.rules]))
    t = np.linspace(0.0, tau * draw(st.floats(0.5, 5.0)), 50)
    u0 = np.array([lo + w * draw(st.sampled_from([0.0, 0.3, 1.0])), lo + w * draw(unit)])

    def speed():
        return lo + w * draw(st.floats(0.02, 0.98))

    kind = draw(st.sampled_from(["constant", "samples", "time", "controller", "rpm"]))
    if kind == "constant":
        values = np.array([float(curve(speed())), float(curve(speed()))])
        per = [lambda tt, u, v=v: float(v) for v in values]
        return model, t, u0, {"thrust": values}, per, ()
    if kind == "samples":
        # corners on output times, so the programme sampled on t is exactly this one
        values = np.stack([np.interp(t, t[::7], curve(np.array([speed() for _ in t[::7]])))
                           for _ in range(2)])
        per = [lambda tt, u, v=v: float(np.interp(tt, t, v)) for v in values]
        return model, t, u0, {"thrust": values}, per, t[::7]
    if kind == "time":
        a, b = sorted([float(curve(speed())), float(curve(speed()))])
        omega = 2 * np.pi * draw(st.floats(0.5, 4.0)) / t[-1]

        def f_time(tt, u):
            return a + (b - a) * (0.5 + 0.5 * math.sin(omega * tt)) + 0.0 * u

        return model, t, u0, {"thrust": f_time}, [f_time, f_time], ()
    if kind == "controller":
        # saturated P speed controller: state feedback T(u)
        u_ref = speed()
        t_min, t_max = sorted([float(curve(speed())), float(curve(speed()))])
        t_min, t_max = min(t_min, float(curve(u_ref))), max(t_max, float(curve(u_ref)))
        gain = 10 ** draw(st.floats(0, 1.5)) * (float(curve(hi)) - float(curve(lo))) / w

        def f_ctrl(tt, u):
            return np.clip(float(curve(u_ref)) + gain * (u_ref - np.asarray(u)), t_min, t_max)

        per = [lambda tt, u: float(f_ctrl(tt, u))] * 2
        return model, t, u0, {"thrust": f_ctrl}, per, ()
    # propeller at a shaft speed that is steady at a speed in the range
    prop = model.propeller
    target = speed()
    n = float(prop.shaft_speed_for(target, float(curve(target))))
    per = [lambda tt, u: float(prop.net_thrust(u, n))] * 2
    return model, t, u0, {"rpm": 60.0 * n}, per, ()


def exact(model, thrust, t, u0, breaks=()):
    """solve_ivp on ``model.curve``, restarted at the thrust's corners ``breaks``."""
    curve, m = model.curve, model.total_mass
    dlo, dhi = curve.domain
    scale = max(1.0, *(abs(x) for x in model.speed_range))

    def rhs(tt, y):
        return [(thrust(tt, y[0]) - float(curve(min(max(y[0], dlo), dhi)))) / m]

    edges = np.unique(np.concatenate([[t[0], t[-1]], [b for b in breaks if t[0] < b < t[-1]]]))
    out, y0 = np.empty(len(t)), u0
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        sel = (t >= a) & (t <= b)
        sol = solve_ivp(rhs, (a, b), [y0], method="DOP853", t_eval=t[sel], rtol=REF_RTOL,
                        atol=1e-14 * scale, dense_output=True)
        assert sol.status == 0, sol.message
        out[sel] = sol.y[0]
        y0 = float(sol.sol(b)[0])
    return out


@settings(SETTINGS, max_examples=40)
@given(scenarios())
def test_simulated_bounds_enclose_the_exact_speed(case):
    model, t, u0, kwargs, per, breaks = case
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DomainWarning)
        res = model.simulate(t=t, u0=u0, **kwargs)
    for a in (res.nominal, res.lower, res.upper, res.band, res.numerical_margin):
        assert not np.isnan(a).any()
    exits = {e.scenario for e in res.exits if e.trajectory in ("lower", "upper")}
    for i in range(len(u0)):
        ref = exact(model, per[i], t, u0[i], breaks)
        valid = res.valid[i]
        if i in exits:
            assert not valid.all()
        slack = SLACK * np.maximum(1.0, np.abs(ref))
        assert np.all((res.lower[i] - ref <= slack) | ~valid), np.max(res.lower[i] - ref)
        assert np.all((ref - res.upper[i] <= slack) | ~valid), np.max(ref - res.upper[i])
        assert np.all(((res.lower[i] <= res.nominal[i]) & (res.nominal[i] <= res.upper[i]))
                      | ~valid)
