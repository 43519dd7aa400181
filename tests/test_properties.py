"""Property tests (hypothesis) of the Takagi-Sugeno surge model and its bounds.

Random curves (power laws with exponents 1.2-3.5, PCHIP tables with humps and
inflections, odd polynomials; a third of the ranges astern, across zero), random
overlapping memberships (``trapmf``/``trimf`` chains without gaps, ``gaussmf``),
random tolerances and random thrust programmes, including state feedback, through
every input path of the compiled engine (``Programme`` corners with true jumps and
pulses, one row per scenario, ``numba.njit`` laws, ``SpeedFeedback``, ``shaft_speed=``
programmes, ``outputs="summary"``/``"final"``). The properties are the guarantees of
docs/ts_model.md: normalised weights sum to one, every weight vanishes outside its
rule's interval, the blended lines enclose R(u), and the simulated bounds enclose an
independent ``solve_ivp`` solution wherever ``result.valid``; nothing is NaN. Known
violations are tracked by strict xfail tests at the end.
"""

from __future__ import annotations

import math
import warnings

import numba
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from fuzzyship.controllers import SpeedFeedback
from fuzzyship.curves import PolynomialResistance, PowerLaw, TabulatedResistance
from fuzzyship.errors import DomainWarning, ParameterError
from fuzzyship.linearize import linearize
from fuzzyship.membership import Membership
from fuzzyship.model import Regime, SurgeModel
from fuzzyship.programme import Programme, as_drive
from fuzzyship.propulsion import Propeller

SETTINGS = settings(deadline=None, max_examples=30, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
REF_RTOL = 1e-12
SLACK = 1e-10  # [per max(1, |u|)]: 100 times the reference's tolerance

unit = st.floats(0.0, 1.0)


@st.composite
def ranges(draw, hi=None):
    if hi is None:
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
    force = 10 ** draw(st.floats(0, 3)) * force
    assume(np.all(np.diff(force) > 0))  # speeds a rounding apart: a flat step, refused
    return TabulatedResistance(speed, force)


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


def scaled(curve, factor):
    """``curve`` times ``factor`` [N/N]: the same shape at another force scale."""
    if isinstance(curve, PowerLaw):
        return PowerLaw(curve.coefficient * factor, curve.exponent)
    if isinstance(curve, PolynomialResistance):
        return PolynomialResistance(tuple(c * factor for c in curve.coefficients))
    return TabulatedResistance(curve.speed, curve.force * factor)


@st.composite
def models(draw, unit=False):
    """A random model; ``unit=True`` draws one on a range ending at 1 m/s with
    R(1 m/s) = 1 N and a mass of 1-100 kg, the scale the fixed njit laws below are
    written for."""
    lo, hi = draw(ranges(1.0 if unit else None))
    curve = draw(curves(lo, hi))
    if unit:
        curve = scaled(curve, 1.0 / float(curve(hi)))
    mfs = draw(memberships(lo, hi))
    whole = linearize(curve, lo, hi).speed_band  # 0 for a linear R: one exact rule
    tol = (whole or 0.01 * (hi - lo)) * 10 ** draw(st.floats(-1.3, 0.3))
    r_hi = float(curve(hi))
    prop = Propeller((r_hi / 2000.0) ** 0.25, (0.5, -draw(st.floats(0.1, 0.6))),
                     wake_fraction=0.2, thrust_deduction=0.15)
    try:
        return SurgeModel(mass=10 ** draw(st.floats(0, 2 if unit else 6)), curve=curve,
                          speed_range=(lo, hi),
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
    u0 = np.clip([lo + w * draw(st.sampled_from([0.0, 0.3, 1.0])), lo + w * draw(unit)], lo, hi)

    def speed():
        return lo + w * draw(st.floats(0.02, 0.98))

    kind = draw(st.sampled_from(["constant", "samples", "time", "controller", "shaft_speed"]))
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
    return model, t, u0, {"shaft_speed": n}, per, ()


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


# -- every input path of the compiled engine ------------------------------------------------
#
# Each property below drives random models through one input path of
# fuzzyship.programme.as_drive and checks the bounds against solve_ivp (DOP853, rtol
# REF_RTOL) restarted at every corner and jump of the programme, each piece evaluating the
# force one-sided (on the segment in force at the piece's midpoint), so that the reference
# never straddles a jump. Four input classes violate the enclosure today; the properties
# leave out the three they fail on deterministically, and strict xfail tests at the end of
# the file track all four: a force with a kink inside a step (a saturation that binds: a
# kink in u; a shaft-speed ramp through zero: a kink in t between corners, which the
# shaft-speed property may still draw), corners closer than 1e-12 of the steepest ramp's duration
# (near-jumps), and summary extremes inside an integration step (ramps).


@numba.njit(cache=True)
def njit_speed_hold(t, u):
    """Smoothly saturated P control to 0.6 m/s for a unit model (R(1 m/s) = 1 N):
    about 1 N below 0.4 m/s and -0.15 N at 1 m/s, so the true speed stays in range."""
    return 0.45 + 0.6 * math.tanh(10.0 * (0.6 - u))


@numba.njit(cache=True)
def njit_surging(t, u):
    """The same law with a surging set point: time and state feedback together."""
    return 0.45 + 0.6 * math.tanh(10.0 * (0.6 - u) + 0.5 * math.sin(0.7 * t))


NJIT_LAWS = {"hold": njit_speed_hold, "surging": njit_surging}


def sided(times, values, tt, mid):
    """Programme ``(times, values)`` at ``tt`` on the segment in force at ``mid``: the
    one-sided value at a corner or jump of the piece that contains ``mid``."""
    values = np.asarray(values, dtype=float)
    k = int(np.searchsorted(times, mid, side="right")) - 1
    if k < 0:
        return values[..., 0]
    if k >= len(times) - 1:
        return values[..., -1]
    t0, t1 = times[k], times[k + 1]
    lam = min(max((tt - t0) / (t1 - t0), 0.0), 1.0)
    return values[..., k] + lam * (values[..., k + 1] - values[..., k])


def exact_sided(model, force, t, u0, edges=()):
    """solve_ivp (DOP853, rtol REF_RTOL) on ``model.curve`` driven by ``force(t, u,
    mid)``, restarted at every time of ``edges`` inside ``t``; the speeds at ``t``."""
    curve, m = model.curve, model.total_mass
    dlo, dhi = curve.domain
    scale = max(1.0, *(abs(x) for x in model.speed_range))
    cuts = np.unique(np.concatenate([[t[0], t[-1]], [e for e in edges if t[0] < e < t[-1]]]))
    out, y0 = np.empty(len(t)), float(u0)
    out[0] = y0
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        def rhs(tt, y, mid=0.5 * (a + b)):
            u = min(max(y[0], dlo), dhi)
            return [(float(force(tt, y[0], mid)) - float(curve(u))) / m]

        sel = (t > a) & (t <= b)
        sol = solve_ivp(rhs, (a, b), [y0], method="DOP853", rtol=REF_RTOL,
                        atol=1e-14 * scale, dense_output=True)
        assert sol.status == 0, sol.message
        if sel.any():
            out[sel] = sol.sol(t[sel])[0]
        y0 = float(sol.y[0, -1])
    return out


def programme_force(prog, row=0):
    """``force(t, u, mid)`` of one row of a thrust :class:`Programme`, one-sided."""
    values = np.atleast_2d(prog.values)[row]
    return lambda tt, u, mid: float(sided(prog.times, values, tt, mid))


def assert_encloses(res, refs):
    """``lower <= exact <= upper`` (and the nominal between) wherever ``res.valid``;
    ``refs`` holds one exact trajectory per scenario (one for a scalar run)."""
    lower, upper, nominal, valid = (np.atleast_2d(a) for a in
                                    (res.lower, res.upper, res.nominal, res.valid))
    for a in (lower, upper, nominal, np.atleast_2d(res.numerical_margin)):
        assert not np.isnan(a).any()
    exits = {e.scenario for e in res.exits if e.trajectory in ("lower", "upper")}
    for i, ref in enumerate(refs):
        if i in exits:
            assert not valid[i].all()
        slack = SLACK * np.maximum(1.0, np.abs(ref))
        ok = valid[i]
        assert np.all((lower[i] - ref <= slack) | ~ok), (i, np.max(lower[i] - ref))
        assert np.all((ref - upper[i] <= slack) | ~ok), (i, np.max(ref - upper[i]))
        assert np.all(((lower[i] <= nominal[i]) & (nominal[i] <= upper[i])) | ~ok)


def start_speeds(draw, model, n):
    """``n`` start speeds: an end or 30 % of the range, then anywhere in it."""
    lo, hi = model.speed_range
    first = [lo + (hi - lo) * draw(st.sampled_from([0.0, 0.3, 1.0]))]
    return np.clip(first + [lo + (hi - lo) * draw(unit) for _ in range(n - 1)], lo, hi)


def horizon(draw, model):
    """A few time constants of ``model`` [s]."""
    tau = model.total_mass / float(np.median([r.slope for r in model.rules]))
    return tau * draw(st.floats(0.5, 5.0))


def thrust_level(draw, model):
    """Draws thrusts [N] that hold speeds inside the range: the true speed stays there."""
    lo, hi = model.speed_range
    return lambda: float(model.curve(lo + (hi - lo) * draw(st.floats(0.02, 0.98))))


@st.composite
def programmes(draw, t, rows, level, flat=False):
    """A :class:`Programme` over ``t`` with ``rows`` rows of ``level()`` values: random
    corners (some before ``t[0]`` or after ``t[-1]``), some of them true jumps (a repeated
    time), a quarter of them on an output time, and up to two short pulses (two jumps
    closer together than the outputs); ``flat`` holds the value between corners (every
    corner a jump). Distinct corners are at least 1e-6 of the span apart (closer ones: see
    the xfail tests)."""
    t0, span = float(t[0]), float(t[-1] - t[0])
    gaps = draw(st.lists(st.floats(1e-3, 0.6), min_size=1, max_size=6))
    times, cols = [], []
    for x in t0 + span * (np.cumsum(gaps) - 0.1):
        if draw(st.integers(0, 3)) == 0:  # on an output time
            x = float(t[np.argmin(np.abs(t - x))])
        if times and x <= times[-1]:  # snapped onto or before the last corner
            continue
        jumps = flat or draw(st.booleans())
        if flat and cols:  # hold the last value up to the jump
            times.append(x)
            cols.append(cols[-1])
        times.append(x)
        cols.append([level() for _ in range(rows)])
        if jumps and not flat:  # twice: a jump at x
            times.append(x)
            cols.append([level() for _ in range(rows)])
    before = Programme(times, np.array(cols).T)
    for _ in range(draw(st.integers(0, 2))):  # a pulse of 1e-4..3e-2 of the span
        start = t0 + span * draw(st.floats(0.02, 0.95))
        width = span * 10 ** draw(st.floats(-4.0, -1.5))
        height = [level() for _ in range(rows)]
        for x, pair in ((start, (before(start), height)),
                        (start + width, (height, before(start + width)))):
            for value in pair:
                times.append(x)
                cols.append(np.broadcast_to(value, (rows,)).tolist())
    order = np.argsort(times, kind="stable")
    times = np.asarray(times)[order]
    values = np.asarray(cols)[order].T
    distinct, count = np.unique(times, return_counts=True)
    assume(count.max() <= 2)  # a pulse landed on a jump: drawn again
    assume(np.all(np.diff(distinct) > 1e-6 * span))  # not a near-jump (xfail tests)
    return Programme(times, values[0] if rows == 1 else values)


def quiet(model, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DomainWarning)
        return model.simulate(*args, **kwargs)


@settings(SETTINGS, max_examples=60)
@given(st.data())
def test_programme_with_jumps_and_pulses_is_enclosed(data):
    """(a) one Programme, shared by a batch or for a scalar run, between sparse outputs."""
    draw = data.draw
    model = draw(models())
    end = horizon(draw, model)
    # sparse outputs, from t0 = 0 or another start: each trajectory keeps its own clock
    t = end * (draw(st.sampled_from([0.0, -0.5, 2.0])) + np.linspace(0.0, 1.0,
                                                                     draw(st.integers(2, 8))))
    prog = draw(programmes(t, 1, thrust_level(draw, model)))
    n = draw(st.sampled_from([None, 2]))
    u0 = start_speeds(draw, model, n or 1)
    res = quiet(model, prog, t, u0[0] if n is None else u0)
    force = programme_force(prog)
    assert_encloses(res, [exact_sided(model, force, t, x, prog.times) for x in u0])


@settings(SETTINGS, max_examples=40)
@given(st.data())
def test_programme_rows_per_scenario_are_enclosed(data):
    """(b) one row of corner values per scenario: values of shape (n, P)."""
    draw = data.draw
    model = draw(models())
    n = draw(st.integers(2, 3))
    t = np.linspace(0.0, horizon(draw, model), draw(st.integers(2, 30)))
    prog = draw(programmes(t, n, thrust_level(draw, model)))
    u0 = start_speeds(draw, model, n)
    res = quiet(model, prog, t, u0)
    assert_encloses(res, [exact_sided(model, programme_force(prog, i), t, u0[i], prog.times)
                          for i in range(n)])


@settings(SETTINGS, max_examples=30)
@given(models(unit=True), st.sampled_from(sorted(NJIT_LAWS)), st.data())
def test_njit_feedback_is_enclosed(model, name, data):
    """(c) a numba.njit law f(t, u), compiled into the engine's loop."""
    law = NJIT_LAWS[name]
    t = np.linspace(0.0, horizon(data.draw, model), 30)
    u0 = start_speeds(data.draw, model, 2)
    res = quiet(model, law, t, u0)

    def force(tt, u, mid):
        return law(float(tt), float(u))

    assert_encloses(res, [exact_sided(model, force, t, x) for x in u0])


@settings(SETTINGS, max_examples=40)
@given(st.data())
def test_speed_feedback_runs_compiled_and_is_enclosed(data):
    """(d) SpeedFeedback with constant limits and a constant or Programme reference. The
    limits hold the demand at every speed of the range (a saturation that binds puts a
    kink in T(u): see the xfail tests)."""
    draw = data.draw
    model = draw(models())
    lo, hi = model.speed_range

    def speed():
        return lo + (hi - lo) * draw(st.floats(0.02, 0.98))

    t = np.linspace(0.0, horizon(draw, model), draw(st.integers(2, 30)))
    if draw(st.booleans()):
        reference = speed()
        edges, at = (), np.array([reference])
    else:
        reference = draw(programmes(t, 1, speed))
        edges, at = reference.times, reference.values
    gain = 10 ** draw(st.floats(-1, 1.5)) * (float(model.curve(hi)) - float(model.curve(lo)))
    gain /= hi - lo
    held = model.thrust_for_speed(at)
    room = 10 ** draw(st.floats(-3, 0)) * float(np.ptp(model.curve(np.array([lo, hi]))))
    limits = (float(np.min(held + gain * (at - hi))) - room,
              float(np.max(held + gain * (at - lo))) + room)
    law = SpeedFeedback(model, reference, gain, thrust_limits=limits)
    u0 = start_speeds(draw, model, 2)
    assert as_drive(model, law, None, t, 2).compiled
    res = quiet(model, law, t, u0)

    def force(tt, u, mid):
        r = reference
        if isinstance(reference, Programme):
            r = float(sided(reference.times, reference.values, tt, mid))
        demand = float(model.thrust_for_speed(r)) + gain * (r - u)
        return min(max(demand, limits[0]), limits[1])

    assert_encloses(res, [exact_sided(model, force, t, x, edges) for x in u0])


@settings(SETTINGS, max_examples=40)
@given(st.data())
def test_summary_and_final_bracket_the_exact_extremes(data):
    """(e) outputs='summary' and 'final' from two output times: the extremes come from
    the integration's step ends. Held programmes (jumps and pulses), whose exact extremes
    lie at corners, for the extremes; any programme for the final value."""
    draw = data.draw
    model = draw(models())
    t = np.array([0.0, horizon(draw, model)])
    n = draw(st.integers(1, 2))
    flat = draw(st.booleans())
    prog = draw(programmes(t, n, thrust_level(draw, model), flat=flat))
    u0 = start_speeds(draw, model, n)
    summary = quiet(model, prog, t, u0, outputs="summary")
    final = quiet(model, prog, t, u0, outputs="final")
    assert final.minimum is None and not summary.has_trajectories
    # the exact speed on a fine grid with every corner: any of its values lies within the
    # exact extremes, so a bound beyond one of them is a violation
    inner = prog.times[(prog.times > t[0]) & (prog.times < t[-1])]
    fine = np.unique(np.concatenate([np.linspace(t[0], t[-1], 201), inner]))
    exits = {e.scenario for r in (summary, final) for e in r.exits
             if e.trajectory in ("lower", "upper")}
    for i in set(range(n)) - exits:
        ref = exact_sided(model, programme_force(prog, i), fine, u0[i], prog.times)
        slack = SLACK * np.maximum(1.0, np.abs(ref))
        for res in (summary, final):
            assert res.final.lower[i] <= ref[-1] + slack[-1], (i, res.final.lower[i] - ref[-1])
            assert ref[-1] <= res.final.upper[i] + slack[-1], (i, ref[-1] - res.final.upper[i])
        if flat:
            low, high = np.argmin(ref), np.argmax(ref)
            assert summary.minimum.lower[i] <= ref[low] + slack[low], \
                (i, summary.minimum.lower[i] - ref[low])
            assert summary.maximum.upper[i] >= ref[high] - slack[high], \
                (i, ref[high] - summary.maximum.upper[i])


@settings(SETTINGS, max_examples=30)
@given(st.data())
def test_shaft_speed_programme_with_a_propeller_is_enclosed(data):
    """(f) A shaft speed given as a Programme (jumps and pulses included) to the model's
    propeller."""
    draw = data.draw
    model = draw(models())
    prop = model.propeller
    lo, hi = model.speed_range

    def shaft_speed():  # [rev/s]
        target = lo + (hi - lo) * draw(st.floats(0.02, 0.98))
        return float(prop.shaft_speed_for(target, float(model.curve(target))))

    t = np.linspace(0.0, horizon(draw, model), draw(st.integers(2, 30)))
    n = draw(st.integers(1, 2))
    prog = draw(programmes(t, n, shaft_speed))
    u0 = start_speeds(draw, model, n)
    res = quiet(model, t=t, u0=u0, shaft_speed=prog)
    refs = []
    for i in range(n):
        shaft = programme_force(prog, i)

        def force(tt, u, mid, shaft=shaft):
            return float(prop.net_thrust(u, shaft(tt, u, mid)))

        refs.append(exact_sided(model, force, t, u0[i], prog.times))
    assert_encloses(res, refs)


# -- known violations: minimal reproducers, tracked until the engine is fixed ---------------


def linear_model():
    """R(u) = u N on [0, 1] m/s, 1 kg, one exact rule: nominal = lower = upper up to the
    numerical margin, so any integration error beyond the margin shows."""
    return SurgeModel(mass=1.0, curve=PolynomialResistance((1.0,)), speed_range=(0.0, 1.0),
                      tolerance=0.01,
                      regimes=[Regime("all", Membership("trapmf", (0, 0, 1, 1)))])


def _knee_case():
    model = linear_model()
    # T = clip(0.6 + 5 (0.6 - u), -0.2, 1): saturated (T = 1) below the knee u = 0.52
    law = SpeedFeedback(model, 0.6, 5.0, thrust_limits=(-0.2, 1.0))

    def python(tt, u):  # the same law as a Python callable
        return np.clip(3.6 - 5.0 * np.asarray(u), -0.2, 1.0)

    assert np.allclose(law(0.0, np.array([0.3, 0.52, 0.7])), python(0.0, [0.3, 0.52, 0.7]))
    # exact: u' = 1 - u up to the knee at t1 = ln(0.55/0.48), then u' = 3.6 - 6 u
    t1 = math.log(0.55 / 0.48)
    exact = 0.6 - 0.08 * math.exp(-6.0 * (0.16 - t1))
    return model, law, python, exact


def test_a_saturation_knee_of_the_built_in_feedback_ends_a_step():
    """The engine knows SpeedFeedback's saturation: a step that would cross its knee is
    cut there, as at a blend kink, so the margin holds (it failed by 5.1e-7 m/s before)."""
    model, law, _, exact = _knee_case()
    res = model.simulate(law, [0.0, 0.16], 0.45)
    assert res.lower[-1] <= exact + SLACK and exact <= res.upper[-1] + SLACK, \
        (res.upper[-1], exact, res.numerical_margin[-1])


@pytest.mark.xfail(strict=True, reason="a kink of a user's T(u) (a binding saturation) "
                   "inside a step defeats the embedded error estimate: exact - upper = 5.1e-7 "
                   "m/s against a margin of 8.3e-9 (the same for njit callables); the engine "
                   "cannot see inside a user's callable")
def test_a_saturation_knee_of_a_python_callable_inside_a_step_stays_enclosed():
    model, _, python, exact = _knee_case()
    res = model.simulate(python, [0.0, 0.16], 0.45)
    assert res.lower[-1] <= exact + SLACK and exact <= res.upper[-1] + SLACK, \
        (res.upper[-1], exact, res.numerical_margin[-1])


def test_a_bound_grazing_a_moving_saturation_knee_stays_enclosed():
    """The clipped law of benchmarks/stress.py (njit-clip seed 2961073430): a bound that
    grazes the law's moving saturation knee. It was off by 3.27e-4 m/s against a margin
    of 1.1e-7 at t = 12.86 s, and marked as a known miss, until steps stopped restarting
    small after each kink of the blend (engine._resumed_step). The engine still cannot
    see the knee inside a Python callable (the test above is still a miss): this passes
    because the steps now fall differently, so it guards the case, not the limitation."""
    lo = 0.20745708749582917
    model = SurgeModel(
        mass=71.91003371263066, curve=PowerLaw(1.0, 1.4599692540727984), speed_range=(lo, 1.0),
        tolerance=0.007019770204683562, regimes=[
            Regime("r0", Membership("trapmf", (lo, lo, 0.42852109966265073,
                                               0.4358807724350283))),
            Regime("r1", Membership("trapmf", (0.41868701505379324, 0.4342424200268213,
                                               0.4583592868831018, 0.4667295615982444))),
            Regime("r2", Membership("trapmf", (0.4581189961337491, 0.46468837190540596,
                                               0.4758590097360533, 0.49086270769520357))),
            Regime("r3", Membership("trapmf", (0.48455352574344424, 0.4936467333305255,
                                               1.0, 1.0)))])

    def law(tt, u):  # clipped P control with a surging set point: the knee moves
        return np.clip(0.5 + 0.4 * np.sin(0.7 * np.asarray(tt)) + 5.0 * (0.6 - np.asarray(u)),
                       -0.2, 1.0)

    t = np.linspace(0.0, 73.50681784835497, 81)
    u0 = 0.9769865813629827
    res = model.simulate(law, t, u0)
    ref = exact_sided(model, lambda tt, u, mid: float(law(tt, u)), t, u0)
    assert_encloses(res, [ref])


def test_a_shaft_speed_ramp_through_zero_stays_enclosed():
    prop = Propeller(0.25, (0.5, -0.5), wake_fraction=0.2, thrust_deduction=0.15)
    model = SurgeModel(mass=8.0, curve=PolynomialResistance((0.7,)), speed_range=(-5.0, 10.0),
                       tolerance=0.01,
                       regimes=[Regime("all", Membership("trapmf", (-5, -5, 10, 10)))],
                       propeller=prop)
    prog = Programme([0.0, 0.3], [-5.0, 5.0])  # [rev/s]; n = 0 at 0.15 s, between corners
    t = np.array([0.0, 0.294])
    res = model.simulate(t=t, u0=-3.0, shaft_speed=prog)

    def force(tt, u, mid):
        return float(prop.net_thrust(u, float(prog(tt))))

    # the reference restarts at the zero crossing too
    assert_encloses(res, [exact_sided(model, force, t, -3.0, [0.15])])


def test_a_near_jump_keeps_the_other_corners():
    model = SurgeModel(mass=1000.0, added_mass=100.0, curve=PowerLaw(20.0, 2.0),
                       speed_range=(0.0, 10.0), tolerance=0.2,
                       regimes=[Regime("slow", Membership("trapmf", (0, 0, 3, 5))),
                                Regime("fast", Membership("trapmf", (3, 5, 10, 10)))])
    prog = Programme([0.0, 10.0, 10.0 + 1e-12, 30.0, 60.0], [400, 400, 1800, 900, 900])
    t = np.linspace(0.0, 60.0, 13)
    res = model.simulate(prog, t, 0.5)
    assert_encloses(res, [exact_sided(model, programme_force(prog), t, 0.5, prog.times)])


def test_summary_minimum_inside_a_step_is_bracketed():
    model = linear_model()
    res = model.simulate(Programme([0.0, 1.0], [0.0, 1.0]), [0.0, 1.0], 0.5,
                         outputs="summary")
    # u' = t - u from 0.5: u = t - 1 + 1.5 exp(-t), least at t = ln 1.5 where u = ln 1.5
    assert res.minimum.lower <= math.log(1.5) + SLACK, res.minimum.lower - math.log(1.5)


# -- interval parameters: every member of the family is enclosed ----------------------------
#
# A member is ``m du/dt = T(t, u; w, t_d) - k R(u - c(t)) + d(t)`` with constant ``k, m, w,
# t_d`` in their intervals and histories ``c(t)``, ``d(t)`` inside their bounds
# (docs/uncertainty.md). Its exact speed comes from solve_ivp as above, restarted at the
# programme's corners and at the switch times of a switching history.


@st.composite
def uncertainties(draw, model):
    """A random :class:`~fuzzyship.uncertainty.Uncertainty` for ``model``: sub-intervals
    of k in (0.5, 1.5), of the mass within 20 % of the model's, of a force within 20 % of
    R(hi), of a current within 20 % of the range (astern ranges; else only c <= 0), and of
    w and t_d in [0, 0.4] (a propeller with a linear K_T)."""
    from fuzzyship.uncertainty import Uncertainty

    lo, hi = model.speed_range

    def sub(a, b):
        x, y = sorted(draw(st.floats(a, b)) for _ in range(2))
        return x, y

    kw = {}
    if draw(st.booleans()):
        kw["resistance_factor"] = sub(0.5, 1.5)
    if draw(st.booleans()):
        m = model.total_mass
        kw["mass"] = sub(0.8 * m, 1.2 * m)
    if draw(st.booleans()):
        r = 0.2 * float(model.curve(hi))
        kw["disturbance_force"] = sub(-r, r)
    if draw(st.integers(0, 2)) > 0:
        c = 0.2 * (hi - lo)
        kw["current"] = sub(-c, c if lo < 0 else 0.0)
    prop = model.propeller
    if prop is not None and prop.degree <= 1:
        if draw(st.booleans()):
            kw["wake_fraction"] = sub(0.0, 0.4)
        if draw(st.booleans()):
            kw["thrust_deduction"] = sub(0.0, 0.4)
    if not kw:
        kw["resistance_factor"] = sub(0.5, 1.5)
    unc = Uncertainty(**kw)
    try:
        unc.check(model)
    except ParameterError as exc:  # a current on a curve that does not increase
        assert "increases with speed" in str(exc), str(exc)
        kw.pop("current")
        unc = Uncertainty(**kw) if kw else Uncertainty(resistance_factor=(1.0, 1.0))
    return unc


def _interval_of(unc, name, default):
    iv = getattr(unc, name)
    return (default, default) if iv is None else (float(iv[0]), float(iv[1]))


def held(value):
    """A constant history ``h(t, mid) = value``."""
    return lambda tt, mid: value


def history(draw, lo, hi, t):
    """``(h(t, mid), switch times)``: a constant, a smooth or a switching history in
    [lo, hi]; a switching one is one-sided (its value on the piece that holds ``mid``)."""
    kind = draw(st.sampled_from(["low", "high", "interior", "smooth", "switch"]))
    if kind in ("low", "high", "interior"):
        v = lo if kind == "low" else hi if kind == "high" else lo + (hi - lo) * draw(unit)
        return held(v), ()
    span = float(t[-1] - t[0])
    if kind == "smooth":
        f1, f2 = (2 * np.pi * draw(st.floats(0.2, 4.0)) / span for _ in range(2))
        ph = draw(st.floats(0.0, 2 * np.pi))
        mid_, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        return (lambda tt, mid: mid_ + half * math.sin(f1 * tt + ph) * math.cos(f2 * tt)), ()
    times = np.sort(t[0] + span * np.array(draw(st.lists(st.floats(0.01, 0.99), min_size=1,
                                                         max_size=5, unique=True))))
    values = [lo + (hi - lo) * draw(st.sampled_from([0.0, 1.0, draw(unit)]))
              for _ in range(times.size + 1)]

    def h(tt, mid):
        return values[int(np.searchsorted(times, mid, side="right"))]

    return h, tuple(times)


def exact_member(model, force, t, u0, edges, k, m, d, c):
    """The exact speed of one member: ``m u' = force(t, u, mid, c) - k R(u - c) + d``."""
    curve = model.curve
    dlo, dhi = curve.domain
    scale = max(1.0, *(abs(x) for x in model.speed_range))
    cuts = np.unique(np.concatenate([[t[0], t[-1]], [e for e in edges if t[0] < e < t[-1]]]))
    out, y0 = np.empty(len(t)), float(u0)
    out[0] = y0
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        def rhs(tt, y, mid=0.5 * (a + b)):
            cc = c(tt, mid)
            v = min(max(y[0] - cc, dlo), dhi)
            return [(float(force(tt, y[0], mid, cc)) - k * float(curve(v)) + d(tt, mid)) / m]

        sel = (t > a) & (t <= b)
        sol = solve_ivp(rhs, (a, b), [y0], method="DOP853", rtol=REF_RTOL,
                        atol=1e-14 * scale, dense_output=True)
        assert sol.status == 0, sol.message
        if sel.any():
            out[sel] = sol.sol(t[sel])[0]
        y0 = float(sol.y[0, -1])
    return out


@settings(SETTINGS, max_examples=50)
@given(st.data())
def test_interval_parameters_enclose_every_member(data):
    """Bounds under a random Uncertainty enclose members at corners of the box, at
    interior constants and with smooth and switching histories of d and c, for constant,
    sampled, timed, state-feedback and shaft-speed thrust, Programmes, shaft-speed
    Programmes and SpeedFeedback."""
    import dataclasses

    draw = data.draw
    source = draw(st.sampled_from(["scenario", "programme", "shaft_speed", "feedback"]))
    if source == "scenario":
        model, t, u0, kwargs, per, breaks = draw(scenarios())
        n_rpm = kwargs.get("shaft_speed")
    else:
        model = draw(models())
        t = np.linspace(0.0, horizon(draw, model), draw(st.integers(2, 30)))
        u0 = start_speeds(draw, model, 2)
        n_rpm = None
    lo, hi = model.speed_range
    prop = model.propeller
    unc = draw(uncertainties(model))
    if source == "programme":
        prog = draw(programmes(t, 1, thrust_level(draw, model)))
        kwargs, breaks = {"thrust": prog}, prog.times
        per = [programme_force(prog)] * 2
    elif source == "shaft_speed":
        def shaft_speed():  # [rev/s]
            target = lo + (hi - lo) * draw(st.floats(0.02, 0.98))
            return float(prop.shaft_speed_for(target, float(model.curve(target))))

        prog = draw(programmes(t, 1, shaft_speed))
        kwargs, breaks = {"shaft_speed": prog}, prog.times
        shaft = programme_force(prog)
    elif source == "feedback":
        gain = 10 ** draw(st.floats(-1, 1.5)) * float(np.ptp(model.curve(np.array([lo, hi]))))
        gain /= hi - lo
        ref = lo + (hi - lo) * draw(st.floats(0.02, 0.98))
        steady = float(model.thrust_for_speed(ref))
        room = 10 ** draw(st.floats(-3, 0)) * float(np.ptp(model.curve(np.array([lo, hi]))))
        limits = (steady + gain * (ref - hi) - room, steady + gain * (ref - lo) + room)
        law = SpeedFeedback(model, ref, gain, thrust_limits=limits)
        kwargs, breaks = {"thrust": law}, ()
        per = [lambda tt, u, law=law: float(law(tt, u))] * 2
    k_iv = _interval_of(unc, "resistance_factor", 1.0)
    m_iv = _interval_of(unc, "mass", model.total_mass)
    d_iv = _interval_of(unc, "disturbance_force", 0.0)
    c_iv = _interval_of(unc, "current", 0.0)
    w_iv = _interval_of(unc, "wake_fraction", prop.wake_fraction)
    td_iv = _interval_of(unc, "thrust_deduction", prop.thrust_deduction)
    try:
        res = quiet(model, t=t, u0=u0, uncertainty=unc, **kwargs)
    except ParameterError as exc:  # a current that reverses the water at the start
        assert "no astern range" in str(exc), str(exc)
        assume(False)
    for a in (res.nominal, res.lower, res.upper):
        assert not np.isnan(a).any()

    def force_of(i, w, td):
        if source == "shaft_speed" or n_rpm is not None:
            p = dataclasses.replace(prop, wake_fraction=w, thrust_deduction=td)
            if source == "shaft_speed":
                return lambda tt, u, mid, c: float(p.net_thrust(u - c, shaft(tt, u, mid)))
            return lambda tt, u, mid, c: float(p.net_thrust(u - c, n_rpm))
        if source == "programme":
            return lambda tt, u, mid, c: per[i](tt, u, mid)
        return lambda tt, u, mid, c: per[i](tt, u)

    # the members: the two worst corners, random corners, interior constants, histories
    ivs = (k_iv, m_iv, w_iv, td_iv)
    members = [((k_iv[1], m_iv[1], w_iv[1], td_iv[1]), ("low", "low")),
               ((k_iv[0], m_iv[0], w_iv[0], td_iv[0]), ("high", "high"))]
    for _ in range(2):
        members.append((tuple(iv[draw(st.integers(0, 1))] for iv in ivs), None))
    members.append((tuple(a + (b - a) * draw(unit) for a, b in ivs), None))
    for i in range(len(u0)):
        for j, (params, fixed) in enumerate(members[: 5 if i == 0 else 3]):
            k, m, w, td = params
            if fixed is None:
                d, d_edges = history(draw, *d_iv, t)
                c, c_edges = history(draw, *c_iv, t)
            else:
                d = held(d_iv[0 if fixed[0] == "low" else 1])
                c = held(c_iv[0 if fixed[1] == "low" else 1])
                d_edges = c_edges = ()
            edges = np.concatenate([np.ravel(breaks), d_edges, c_edges])
            ref = exact_member(model, force_of(i, w, td), t, u0[i], edges, k, m, d, c)
            valid = np.atleast_2d(res.valid)[i]
            slack = SLACK * np.maximum(1.0, np.abs(ref))
            lower, upper = np.atleast_2d(res.lower)[i], np.atleast_2d(res.upper)[i]
            assert np.all((lower - ref <= slack) | ~valid), (i, j, np.max(lower - ref))
            assert np.all((ref - upper <= slack) | ~valid), (i, j, np.max(ref - upper))
    nominal = np.atleast_2d(res.nominal)
    ok = np.atleast_2d(res.valid)
    assert np.all(((np.atleast_2d(res.lower) <= nominal) & (nominal <= np.atleast_2d(res.upper)))
                  | ~ok)
