"""The proved margin for a propeller at a shaft-speed programme and for SpeedFeedback
(docs/margin.md §8, §9; issue 13, deliver 1).

References are ``solve_ivp`` (DOP853, rtol 1e-12) on the exact ODE on ``model.curve``,
restarted at every corner of the programme (and every zero of the shaft speed), each
piece evaluating the programme one-sided. A bound may miss a reference by
``SLACK * max(1, |u|)`` for the reference's own error, and nothing more. With interval
parameters, ships at the corners of the family are the references, and every one of
them must be enclosed.

Where the proof is claimed, ``result.rigorous`` is True; where a step is not covered it
is False, with the reason.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fuzzyship import blend, engine
from fuzzyship.controllers import SpeedFeedback
from fuzzyship.curves import PowerLaw
from fuzzyship.membership import Membership
from fuzzyship.model import Regime, SurgeModel
from fuzzyship.programme import Programme, as_drive
from fuzzyship.propulsion import Propeller
from fuzzyship.simulate import _rigour, run_lines
from fuzzyship.uncertainty import Uncertainty, line_rows

SLACK = 1e-9

#: a small propeller for the boats: about 1.6 kN bollard pull at 5 rev/s
SMALL = Propeller(diameter=0.6, kt=(0.5, -0.4), wake_fraction=0.1, thrust_deduction=0.12,
                  water_density=1025.0, max_shaft_speed=9.0)


def boat(exponent=2.0, coefficient=20.0, astern=False, propeller=SMALL):
    """R = c u|u|^(e-1) on [0, 10] m/s (or [-3, 10] with an astern regime), 1100 kg."""
    if astern:
        regimes = [Regime("astern", Membership("trapmf", (-3, -3, -1, 0.5))),
                   Regime("slow", Membership("trapmf", (-1, 0.5, 3, 5))),
                   Regime("fast", Membership("trapmf", (3, 5, 10, 10)))]
    else:
        regimes = [Regime("slow", Membership("trapmf", (0, 0, 3, 5))),
                   Regime("fast", Membership("trapmf", (3, 5, 10, 10)))]
    return SurgeModel(mass=1000.0, added_mass=100.0, curve=PowerLaw(coefficient, exponent),
                      speed_range=(-3.0 if astern else 0.0, 10.0), tolerance=0.2,
                      regimes=regimes, propeller=propeller)


@pytest.fixture(scope="module")
def quadratic():
    return boat(2.0, astern=True)


#: a larger propeller for the boats with near-linear resistance
LARGE = Propeller(diameter=0.8, kt=(0.5, -0.4), wake_fraction=0.1, thrust_deduction=0.1,
                  max_shaft_speed=9.0)


@pytest.fixture(scope="module")
def near_linear():
    """R = 200 u^1.02: the supporting lines nearly touch R, the band is tiny and the
    numerical margin is a good part of what keeps the enclosure."""
    return boat(1.02, 200.0, propeller=LARGE)


@pytest.fixture(scope="module")
def linear():
    """R = 200 u: the supporting lines are R itself, and only the margin encloses."""
    return boat(1.0, 200.0, propeller=LARGE)


def shaft(model, n, t, u0, **kwargs):
    """``simulate`` at the shaft speed ``n`` [rev/s] (the ``rpm=`` spelling of older
    versions takes rev/min)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return model.simulate(t=t, u0=u0, shaft_speed=n, **kwargs)
        except TypeError:
            rpm = Programme(n.times, 60.0 * n.values) if isinstance(n, Programme) else 60.0 * n
            return model.simulate(t=t, u0=u0, rpm=rpm, **kwargs)


def _one_sided(edges, mid):
    k = np.searchsorted(edges, mid)
    lo = edges[k - 1] if k > 0 else -np.inf
    hi = edges[k] if k < edges.size else np.inf
    return np.nextafter(lo, np.inf), np.nextafter(hi, -np.inf)


def exact(model, force, t, u0, edges, k=1.0, m=None, d=0.0, c=0.0):
    """The exact speed of the ship ``m u' = force(t, u) - k R(u - c) + d`` at ``t``,
    restarted at every time in ``edges``; each piece sees ``force`` at times clipped into
    its own open interval (one-sided at a jump)."""
    m = model.total_mass if m is None else m
    curve = model.curve
    edges = np.unique(np.asarray(edges, dtype=float))
    cuts = np.unique(np.concatenate([[t[0], t[-1]], edges[(edges > t[0]) & (edges < t[-1])]]))
    scale = max(1.0, *(abs(x) for x in model.speed_range))
    out = np.empty(t.size)
    out[0] = u0
    y = u0
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        lo, hi = _one_sided(edges, 0.5 * (a + b))
        inside = (t > a) & (t <= b)

        def rhs(tt, yy, lo=lo, hi=hi):
            u = yy[0]
            return [(force(min(max(tt, lo), hi), u) - k * float(curve(u - c)) + d) / m]

        ends = t[inside]
        with_end = ends.size == 0 or ends[-1] != b
        t_eval = np.concatenate([ends, [b]]) if with_end else ends
        sol = solve_ivp(rhs, (a, b), [y], method="DOP853", rtol=1e-12, atol=1e-14 * scale,
                        t_eval=t_eval)
        assert sol.status == 0
        out[inside] = sol.y[0, :-1] if with_end else sol.y[0]
        y = sol.y[0, -1]
    return out


def violations(res, ref) -> int:
    slack = SLACK * np.maximum(1.0, np.abs(ref))
    return int(np.sum(res.lower > ref + slack) + np.sum(ref > res.upper + slack))


def zeros_of(prog):
    """Times where a programme passes through zero inside a segment."""
    times, values = prog.times, np.asarray(prog.values, dtype=float)
    a, b = values[:-1], values[1:]
    k = np.flatnonzero((a * b < 0) & (np.diff(times) > 0))
    return times[k] + a[k] / (a[k] - b[k]) * (times[k + 1] - times[k])


def propeller_force(prop, n_of_t, w=None, ded=None, c=0.0):
    """Net thrust of ``prop`` with wake fraction ``w`` and deduction ``ded``, inflow at
    ``u - c``."""
    p = dataclasses.replace(prop, wake_fraction=prop.wake_fraction if w is None else w,
                            thrust_deduction=prop.thrust_deduction if ded is None else ded)
    return lambda tt, u: float(p.net_thrust(u - c, float(n_of_t(tt))))


def check_propeller(model, n, t, u0, **kwargs):
    res = shaft(model, n, t, u0, on_exit="clip", **kwargs)
    assert res.ok, res.exits
    prog = n if isinstance(n, Programme) else Programme([0.0], [n])
    edges = np.concatenate([prog.times, zeros_of(prog)])
    ref = exact(model, propeller_force(model.propeller, prog), t, u0, edges)
    assert violations(res, ref) == 0, (float(np.max(res.lower - ref)),
                                       float(np.max(ref - res.upper)))
    return res, ref


# -- a propeller at a shaft-speed programme (docs/margin.md §8) -------------------------


@pytest.mark.parametrize("n", [
    5.0,  # constant
    Programme([0.0, 20.0, 50.0], [2.0, 2.0, 8.0]),  # a ramp up
    Programme([0.0, 15.0, 15.0, 30.0, 30.0, 60.0], [6.0, 6.0, 3.0, 3.0, 8.5, 8.5]),  # jumps
    Programme([0.0, 10.0, 40.0, 60.0], [6.0, 6.0, -1.5, -1.5]),  # through zero to astern
    Programme([0.0, 10.0, 10.0, 60.0], [5.0, 5.0, -1.6, -1.6]),  # a jump to astern
], ids=["constant", "ramp", "jumps", "through-zero", "jump-astern"])
def test_a_propeller_is_proved_and_encloses_the_exact_speed(quadratic, n):
    t = np.linspace(0.0, 60.0, 61)
    res, _ = check_propeller(quadratic, n, t, 2.0)
    assert res.rigorous, res.rigour
    assert res.rigour == ""
    assert 0.0 < float(np.max(res.numerical_margin)) < 1e-5


def test_the_container_ship_at_its_rpm_programmes_is_proved(ship):
    for n, u0, end in (
            (Programme([0.0, 100.0, 160.0], [70.0 / 60, 70.0 / 60, 160.0 / 60]), 7.3, 600.0),
            (Programme([0.0, 100.0, 100.0, 600.0], [80 / 60, 80 / 60, 2.0, 2.0]), 6.0, 600.0),
            (Programme([0.0, 50.0, 150.0], [2.0, 2.0, -1.0]), 12.0, 250.0)):  # crash stop
        res, _ = check_propeller(ship, n, np.linspace(0.0, end, 41), u0)
        assert res.rigorous, res.rigour


def test_a_degree_two_kt_is_proved(quadratic):
    model = dataclasses.replace(quadratic, propeller=dataclasses.replace(
        SMALL, kt=(0.5, -0.3, -0.15)))
    n = Programme([0.0, 10.0, 40.0, 60.0], [7.0, 7.0, -1.5, -1.5])
    res, _ = check_propeller(model, n, np.linspace(0.0, 60.0, 31), 3.0)
    assert res.rigorous, res.rigour


def test_a_degree_three_kt_is_not_claimed(quadratic):
    model = dataclasses.replace(quadratic, propeller=dataclasses.replace(
        SMALL, kt=(0.5, -0.3, 0.0, -0.05)))
    res, _ = check_propeller(model, 5.0, np.linspace(0.0, 30.0, 31), 3.0)
    assert not res.rigorous
    assert "degree 3 >= 3" in res.rigour and "error estimate" in res.rigour


def test_a_propeller_with_interval_parameters_encloses_the_family(quadratic):
    unc = Uncertainty(resistance_factor=(0.9, 1.15), mass=(1000.0, 1250.0),
                      disturbance_force=(-40.0, 25.0), current=(-0.3, 0.2),
                      wake_fraction=(0.05, 0.2), thrust_deduction=(0.08, 0.16))
    n = Programme([0.0, 10.0, 10.0, 30.0, 50.0], [4.0, 4.0, 7.5, 7.5, -1.0])
    t = np.linspace(0.0, 50.0, 51)
    res = shaft(quadratic, n, t, 2.5, uncertainty=unc, on_exit="clip")
    assert res.ok and res.rigorous, res.rigour
    edges = np.concatenate([n.times, zeros_of(n)])
    for corner in range(64):
        bit = [(corner >> j) & 1 for j in range(6)]
        if sum(bit) % 2:  # half the corners: every corner of any five of the six
            continue
        pick = [iv[b] for iv, b in zip((unc.resistance_factor, unc.mass, unc.disturbance_force,
                                        unc.current, unc.wake_fraction, unc.thrust_deduction),
                                       bit, strict=True)]
        k, m, d, c, w, ded = (float(x) for x in pick)
        force = propeller_force(quadratic.propeller, n, w=w, ded=ded, c=c)
        ref = exact(quadratic, force, t, 2.5, edges, k=k, m=m, d=d, c=c)
        assert violations(res, ref) == 0, corner


def test_the_margin_matters_with_near_linear_resistance(near_linear):
    """R = 200 u^1.02: the lines leave almost no gap, so the exact speed is within a few
    margins of the computed lines; the widened bounds still enclose it."""
    n = Programme([0.0, 5.0, 5.0, 25.0, 40.0], [3.0, 3.0, 7.0, 7.0, 4.0])
    t = np.linspace(0.0, 40.0, 161)
    res, ref = check_propeller(near_linear, n, t, 1.0)
    assert res.rigorous, res.rigour
    margin = res.numerical_margin
    # without the margin the computed lines are this close to the exact speed
    gap = np.minimum(ref - (res.lower + margin), (res.upper - margin) - ref)[1:]
    assert np.min(gap / margin[1:]) < 10.0


def test_steps_across_a_zero_of_the_shaft_speed_are_not_covered(quadratic):
    """Without the stop at the zero of n, steps straddle it: the proof does not cover
    them, the margin falls back to the estimate, and the result says so."""
    n = Programme([0.0, 40.0], [6.0, -6.0])
    t = np.linspace(0.0, 40.0, 5)
    drive = as_drive(quadratic, None, n, t, None) if _takes_shaft_speed() else as_drive(
        quadratic, None, Programme(n.times, 60.0 * n.values), t, None)
    bare = dataclasses.replace(drive, stops=np.asarray(n.times, dtype=float))
    _, _, res = run_lines(quadratic, bare, t, np.array([2.0]), (0, 1, 2),
                          rows=line_rows(quadratic), hold=True)
    proved = res[1:, :, engine.RESULT_FIELDS.index("proved")]
    assert np.all(proved == 0.0)
    reason = _rigour(quadratic, bare, False, False, res)
    assert "took a step the proof does not cover" in reason and "shaft speed" in reason
    # with the stop the same run is proved
    _, _, res = run_lines(quadratic, drive, t, np.array([2.0]), (0, 1, 2),
                          rows=line_rows(quadratic), hold=True)
    assert np.all(res[1:, :, engine.RESULT_FIELDS.index("proved")] == 1.0)
    assert _rigour(quadratic, drive, False, False, res) == ""


def _takes_shaft_speed() -> bool:
    import inspect

    from fuzzyship.simulate import simulate
    return "shaft_speed" in inspect.signature(simulate).parameters


# -- SpeedFeedback (docs/margin.md §9) ---------------------------------------------------


def feedback_force(model, law):
    ref = law.reference
    lo, hi = law.thrust_limits if law.thrust_limits is not None else (-np.inf, np.inf)

    def force(tt, u):
        r = float(ref(tt)) if isinstance(ref, Programme) else ref
        demand = float(model.thrust_for_speed(r)) + law.gain * (r - u)
        return min(max(demand, lo), hi)

    return force


def check_feedback(model, law, t, u0, **kwargs):
    res = model.simulate(law, t, u0, on_exit="clip", **kwargs)
    assert res.ok, res.exits
    edges = law.reference.times if isinstance(law.reference, Programme) else ()
    ref = exact(model, feedback_force(model, law), t, u0, edges)
    assert violations(res, ref) == 0, (float(np.max(res.lower - ref)),
                                       float(np.max(ref - res.upper)))
    return res, ref


STAIRS = Programme([0.0, 5.0, 5.0, 20.0, 35.0, 35.0, 60.0], [2.0, 2.0, 6.0, 6.0, 8.5, 4.0, 4.0])


@pytest.mark.parametrize(("reference", "limits"), [
    (6.0, None),  # constant reference, no limits
    (6.0, (-500.0, 5000.0)),  # limits that never bind
    (8.0, (0.0, 900.0)),  # the high limit binds while the boat accelerates
    (STAIRS, None),  # jumps and ramps across the blend's kinks
    (STAIRS, (-150.0, 1200.0)),  # and both limits bind
], ids=["constant", "loose-limits", "high-binds", "programme", "programme-limits"])
def test_speed_feedback_is_proved_and_encloses_the_exact_speed(quadratic, reference, limits):
    law = SpeedFeedback(quadratic, reference, 400.0, thrust_limits=limits)
    t = np.linspace(0.0, 60.0, 61)
    res, _ = check_feedback(quadratic, law, t, 2.0)
    assert res.rigorous, res.rigour
    assert 0.0 < float(np.max(res.numerical_margin)) < 1e-5


@pytest.mark.parametrize(("low", "high", "regime"), [
    (0.0, 1000.0, engine._DEMAND_INSIDE),
    (-np.inf, np.inf, engine._DEMAND_INSIDE),
    (0.0, 150.0, engine._DEMAND_CROSSES),  # the demand passes 150 within the part
    (0.0, 50.0, engine._DEMAND_HIGH),
    (120.0, np.inf, engine._DEMAND_CROSSES),
    (300.0, 1000.0, engine._DEMAND_LOW),
    (0.0, 200.0, engine._DEMAND_CROSSES),  # touches the limit at the part's end
    (100.0 - 1e-10, 1000.0, engine._DEMAND_CROSSES),  # within rounding of it
    (100.0 - 1e-6, 1000.0, engine._DEMAND_INSIDE),  # off it by more
])
@pytest.mark.parametrize("form", ["linear", "rational"])
@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["ahead", "astern"])
def test_the_demand_is_placed_against_the_limits_only_where_it_is_sure(low, high, regime,
                                                                       form, sign):
    """The shortcut of docs/margin.md §9: a part whose demand runs from 100 to 200 N is
    given one candidate only when its Bernstein enclosure, widened for rounding, keeps
    it off each limit. The demand is ``TN/TD`` with ``TN = 100 (1 + y)``, ``TD = 1``, or
    ``TN = 100 (1 + y)^2``, ``TD = 1 + y``; astern, every sign is flipped, and the low
    and high limits trade places."""
    work = np.zeros(engine._WK_SIZE)
    if form == "linear":
        tn, td = (100.0, 100.0), (1.0, 0.0)
    else:
        tn, td = (100.0, 200.0, 100.0), (1.0, 1.0)
    work[engine._WK_TN:engine._WK_TN + len(tn)] = np.multiply(sign, tn)
    work[engine._WK_TD:engine._WK_TD + 2] = td
    if sign < 0:
        low, high = -high, -low
        regime = {engine._DEMAND_LOW: engine._DEMAND_HIGH,
                  engine._DEMAND_HIGH: engine._DEMAND_LOW}.get(regime, regime)
    params = np.array([400.0, low, high])
    tnd, tdd = np.int64(len(tn) - 1), np.int64(0 if form == "linear" else 1)
    tnsize, tdsize = float(np.sum(np.abs(tn))), float(np.sum(np.abs(td)))
    assert engine._demand_regime(work, params, tnd, tdd, tnsize, tdsize) == regime


@pytest.mark.parametrize("regime", ["inside", "high", "low", "crossing"])
@pytest.mark.parametrize("line", [1, 2], ids=["lower", "upper"])
def test_the_feedback_proof_bounds_the_sampled_defect_of_a_part(quadratic, regime, line):
    """engine._piece_defect on one constructed part, in each regime of the demand
    against the limits (docs/margin.md §9): its bound of the defect of a quartic that
    is no solution at all (the proof holds for any polynomial) is at least the defect's
    largest value over 4001 points, and, where one candidate is the force, not far
    above it."""
    model = quadratic
    table = model.table
    data, index = table.data, table.index
    edges = data[index[4]:index[4] + index[3] + 1]
    piece = int(np.searchsorted(edges, 6.5) - 1)  # [5.627, 7.371] m/s
    lo_edge, width = edges[piece], edges[piece + 1] - edges[piece]
    # the lower bound's defect is positive where the quartic rises faster than the
    # dynamics allow, the upper's where it falls: one of each, inside the piece
    up = line == 1
    u0 = lo_edge + (0.3 if up else 0.7) * width
    c = np.array([0.4, 0.05, -0.02, 0.01]) * width * (1.0 if up else -1.0)
    h, ref, gain = 0.05, 6.3, 400.0
    x = np.linspace(0.0, 1.0, 4001)
    v = u0 + x * (c[0] + x * (c[1] + x * (c[2] + x * c[3])))
    vdot = (c[0] + x * (2 * c[1] + x * (3 * c[2] + x * 4 * c[3]))) / h
    demand = blend.evaluate(table, ref, blend.NOMINAL) + gain * (ref - v)
    dmin, dmax = float(demand.min()), float(demand.max())
    limits = {"inside": (dmin - 100.0, dmax + 100.0), "high": (dmin - 500.0, dmin - 50.0),
              "low": (dmax + 50.0, dmax + 500.0),
              "crossing": (dmin - 100.0, 0.5 * (dmin + dmax))}[regime]
    law = SpeedFeedback(model, ref, gain, thrust_limits=limits)
    params = as_drive(model, law, None, np.linspace(0.0, 1.0, 3), 1).params
    unc = line_rows(model)[0, line]
    work = np.zeros(engine._WK_SIZE)
    work[engine._WK_V:engine._WK_V + 5] = (u0 - unc[engine.U_SHIFT], *c)
    fpiece = np.int64(np.searchsorted(edges, ref) - 1)
    widen = -1.0 if up else 1.0
    bound, ok = engine._piece_defect(
        data, index, engine.line_slope_bounds(table), np.int64(line), unc, widen,
        np.int64(engine.FORCE_FEEDBACK), params, 0.0, 1.0, h, ref, ref, 0.0,
        np.int64(piece), fpiece, work)
    assert ok
    force = np.clip(demand, *limits)
    defect = vdot - (force - blend.evaluate(table, v, line)) / unc[engine.U_MPOS]
    sampled = h * float(np.max(defect if up else -defect))
    assert sampled > 0.0  # the part is a real test
    assert bound >= sampled * (1.0 - 1e-12)
    if regime != "crossing":
        assert bound <= 1.05 * sampled  # one candidate: the enclosure is tight


def test_speed_feedback_on_the_container_ship_is_proved(ship):
    t = np.linspace(0.0, 400.0, 41)
    ref = Programme([0.0, 50.0, 200.0, 200.0, 400.0], [6.0, 6.0, 11.0, 8.0, 8.0])
    for law in (SpeedFeedback(ship, 9.0, 2e5, thrust_limits=(0.0, 1.5e6)),
                SpeedFeedback(ship, ref, 2e5, thrust_limits=(0.0, 1.2e6))):
        res, _ = check_feedback(ship, law, t, 6.0)
        assert res.rigorous, res.rigour


def test_speed_feedback_with_interval_parameters_encloses_the_family(quadratic):
    unc = Uncertainty(resistance_factor=(0.85, 1.2), mass=(950.0, 1300.0),
                      disturbance_force=(-60.0, 40.0), current=(-0.25, 0.3))
    law = SpeedFeedback(quadratic, STAIRS, 300.0, thrust_limits=(-100.0, 1100.0))
    t = np.linspace(0.0, 60.0, 61)
    res = quadratic.simulate(law, t, 2.0, uncertainty=unc, on_exit="clip")
    assert res.ok and res.rigorous, res.rigour
    force = feedback_force(quadratic, law)
    for k in unc.resistance_factor:
        for m in unc.mass:
            for d, c in zip(unc.disturbance_force, unc.current, strict=True):
                ref = exact(quadratic, force, t, 2.0, STAIRS.times, k=float(k), m=float(m),
                            d=float(d), c=float(c))
                assert violations(res, ref) == 0, (k, m, d, c)


def test_speed_feedback_with_near_linear_resistance(near_linear):
    law = SpeedFeedback(near_linear, Programme([0.0, 10.0, 30.0], [1.0, 1.0, 7.0]), 500.0,
                        thrust_limits=(0.0, 1300.0))
    t = np.linspace(0.0, 40.0, 81)
    res, _ = check_feedback(near_linear, law, t, 1.0)
    assert res.rigorous, res.rigour


@pytest.mark.parametrize("kind", ["shaft speed", "feedback"])
def test_with_linear_resistance_only_the_margin_encloses(linear, kind):
    """R = 200 u: the lines are R, so the computed lines are the exact speed up to the
    integration error, on either side of it; the widened bounds enclose it."""
    t = np.linspace(0.0, 40.0, 161)
    if kind == "feedback":
        law = SpeedFeedback(linear, Programme([0.0, 10.0, 30.0], [1.0, 1.0, 7.0]), 500.0,
                            thrust_limits=(0.0, 1300.0))
        res, ref = check_feedback(linear, law, t, 1.0)
    else:
        n = Programme([0.0, 5.0, 5.0, 25.0, 40.0], [3.0, 3.0, 7.0, 7.0, 4.0])
        res, ref = check_propeller(linear, n, t, 1.0)
    assert res.rigorous, res.rigour
    margin = res.numerical_margin
    gap = np.minimum(ref - (res.lower + margin), (res.upper - margin) - ref)
    assert np.min(gap) < 0.01 * np.max(margin)


def test_callable_limits_or_reference_are_not_claimed(quadratic):
    t = np.linspace(0.0, 20.0, 11)
    law = SpeedFeedback(quadratic, lambda tt: 5.0 + 0.0 * np.asarray(tt), 400.0)
    res = quadratic.simulate(law, t, 2.0)
    assert not res.rigorous
    assert res.rigour == ("SpeedFeedback with a callable reference (a constant or a "
                          "Programme runs compiled, with a proved margin): a Python "
                          "callable, whose margin is the error estimate")


def test_the_force_kinds_are_declared_proved():
    assert set(engine.PROVED_FORCES) == {engine.FORCE_PROGRAMME, engine.FORCE_PROPELLER,
                                         engine.FORCE_FEEDBACK}
