"""The nominal line under interval parameters: when the bounds must hold it, and when not.

The bounds enclose the true ship of every member of the family (``tests/test_uncertainty.py``).
The nominal line is not a member: it is the Takagi-Sugeno midline of the mid-parameter ship.
The comparison principle puts it between the bounds only where its right-hand side lies
between theirs. That holds for intervals of the factor, the mass, the force, the wake
fraction and the thrust deduction, and for a point current. Under a current interval of
positive width it does not hold. The nominal's line then acts on ``u - c_mid`` and the
bounds' lines on ``u - c_hi``, ``u - c_lo``, and a blended line that decreases (a steep
membership ramp) breaks the order. ``benchmarks/stress.py`` batch seed 1384942308 found
this. The model below is that batch's, rounded. Regime ``r2`` rises over 0.3 mm/s at
0.611 m/s, from rule ``r1`` (band 7 mm/s) to rule ``r2`` (band 67 mm/s). There the upper
supporting line drops from 0.572 N to 0.234 N, and the midline from 0.581 N to 0.410 N.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import fuzzyship as fs
from fuzzyship import engine
from fuzzyship.uncertainty import Uncertainty, line_rows
from helpers import stress_module

SLACK = 1e-10
#: The stress batch's box: neither k = 1 nor c = 0 is in it, the model's mass is.
BOX = {"resistance_factor": (1.062, 1.065), "mass": (16860.0, 19860.0),
       "current": (-0.1231, -0.0622)}


@pytest.fixture(scope="module")
def steep():
    """The model of stress batch 1384942308: R = 2.679 u^3.093 N, 18,188.5 kg, a trimf
    regime between two trapezoids, the upper one rising over 0.3 mm/s."""
    return fs.SurgeModel(
        mass=18188.5, curve=fs.PowerLaw(2.679, 3.093), speed_range=(0.2499, 1.0811),
        tolerance=0.3397,
        regimes=[fs.Regime("r0", fs.Membership("trapmf", (0.2499, 0.2499, 0.4158, 0.5243))),
                 fs.Regime("r1", fs.Membership("trimf", (0.4976, 0.5415, 0.6231))),
                 fs.Regime("r2", fs.Membership("trapmf", (0.6109, 0.6112, 1.0811, 1.0811)))])


def _mid(iv):
    return 0.5 * (iv[0] + iv[1])


def _unordered_speed(model, box):
    """The speed [m/s] where the nominal's resistance ``k_mid R_nom(u - c_mid)`` falls
    furthest below the upper bound's ``k_lo R_lo(u - c_hi)``, and that shortfall [N]."""
    (k_lo, _), (_, c_hi) = box["resistance_factor"], box["current"]
    k_mid, c_mid = _mid(box["resistance_factor"]), _mid(box["current"])
    lo, hi = model.speed_range
    u = np.linspace(lo - box["current"][0], hi - c_hi, 20001)
    u = u[(u - box["current"][0] <= hi) & (u - c_hi >= lo)]
    gap = k_lo * model.resistance_bounds(u - c_hi)[0] - k_mid * model.resistance(u - c_mid)
    return float(u[np.argmax(gap)]), float(np.max(gap))


def _exact(model, thrust, t, u0, k, m, c):
    """The true member's speed ``m u' = T - k R(u - c)`` (DOP853, rtol 1e-12)."""
    sol = solve_ivp(lambda tt, y: [(thrust - k * float(model.curve(y[0] - c))) / m],
                    (t[0], t[-1]), [u0], method="DOP853", rtol=1e-12, atol=1e-14, t_eval=t)
    assert sol.status == 0
    return sol.y[0]


def test_the_stress_box_is_a_valid_family_and_its_nominal_is_the_mid_box_ship(steep):
    """A box that holds neither the model's k = 1 nor c = 0 is a family like any other
    (a fouled hull in a known following current): accepted, and the nominal row is the
    box's midpoint, not the model's own parameters."""
    unc = Uncertainty(**BOX)
    unc.check(steep, u0=0.5)
    row = line_rows(steep, unc)[0, 0]
    assert row[engine.U_KPOS] == row[engine.U_KNEG] == pytest.approx(1.0635)
    assert row[engine.U_MPOS] == row[engine.U_MNEG] == pytest.approx(18360.0)
    assert row[engine.U_SHIFT] == pytest.approx(-0.09265)
    assert row[engine.U_FORCE] == 0.0


@pytest.mark.parametrize("box, expected", [
    ({}, True),
    ({"resistance_factor": (0.9, 1.1), "mass": (1.0, 2.0), "disturbance_force": (-1, 1)}, True),
    ({"current": (-0.1, -0.1)}, True),
    ({"current": (np.array([-0.1, 0.0]), np.array([-0.1, 0.0]))}, True),
    ({"current": (-0.1, 0.0)}, False),
    ({"current": (np.array([-0.1, 0.0]), np.array([-0.1, 0.1]))}, False),
    (BOX, False),
])
def test_encloses_nominal_is_false_only_for_a_spread_current(box, expected):
    assert Uncertainty(**box).encloses_nominal is expected


def test_a_known_current_keeps_the_nominal_enclosed():
    """A known current shifts every line alike: a point interval."""
    unc = Uncertainty(resistance_factor=(0.9, 1.1)).shifted(current=-0.05)
    assert unc.encloses_nominal
    assert not Uncertainty(current=(-0.1, 0.0)).shifted(current=-0.05).encloses_nominal


def test_a_spread_current_may_put_the_nominal_outside_but_never_a_member(steep):
    """The stress box: the nominal settles 3.5 cm/s above the upper bound, while the exact
    speed of the mid-box ship and of every corner of the box stays inside."""
    unc = Uncertainty(**BOX)
    assert not unc.encloses_nominal
    us, gap = _unordered_speed(steep, BOX)
    assert gap > 0.05  # N: the nominal's resistance falls below the upper bound's
    k_mid, c_mid = _mid(BOX["resistance_factor"]), _mid(BOX["current"])
    thrust = k_mid * float(steep.resistance(us - c_mid))  # the nominal at rest at us
    t = np.linspace(0.0, 60000.0, 61)
    res = steep.simulate(t=t, u0=us, thrust=thrust, uncertainty=unc, reference=True)
    assert res.valid.all()
    assert res.nominal[-1] - res.upper[-1] > 0.03  # legitimately outside
    inside = (res.lower - SLACK <= res.reference) & (res.reference <= res.upper + SLACK)
    assert inside.all()  # the mid-box ship itself is a member
    for k, m, c in itertools.product(*(BOX[key] for key in ("resistance_factor", "mass",
                                                            "current"))):
        u = _exact(steep, thrust, t, us, k, m, c)
        assert np.all(res.lower - SLACK * np.maximum(1, np.abs(u)) <= u), (k, m, c)
        assert np.all(u <= res.upper + SLACK * np.maximum(1, np.abs(u))), (k, m, c)


@pytest.mark.parametrize("box", [
    {"resistance_factor": (1.062, 1.065), "mass": (16860.0, 19860.0)},
    {**BOX, "current": (-0.09265, -0.09265)},
    {"resistance_factor": (0.95, 1.05), "disturbance_force": (-0.01, 0.01)},
], ids=["no current", "point current", "factor and force"])
def test_without_a_spread_current_the_nominal_is_inside(steep, box):
    """The same model, the same starts and thrusts, the current a point or absent: the
    three lines are ordered and the nominal stays between the bounds."""
    unc = Uncertainty(**box)
    assert unc.encloses_nominal
    us, _ = _unordered_speed(steep, BOX)
    k_mid, c_mid = _mid(BOX["resistance_factor"]), _mid(BOX["current"])
    thrusts = np.array([k_mid * float(steep.resistance(us - c_mid)), 0.3, 0.45, 0.6])
    u0 = np.array([us, 0.3, 0.5, 0.6])
    t = np.linspace(0.0, 60000.0, 61)
    res = steep.simulate(t=t, u0=u0, thrust=thrusts, uncertainty=unc, on_exit="clip")
    ok = (res.lower <= res.nominal) & (res.nominal <= res.upper)
    assert np.all(ok | ~res.valid)
    assert res.valid[:, -1].any()


def test_the_stress_check_reports_the_seed_and_still_fails_an_ordered_nominal():
    """Batch seed 1384942308 of ``benchmarks/stress.py`` (its 14th of the default run, 20
    scenarios): no member outside, the nominal outside under a spread current, reported
    and not failed. The same nominal without a spread current would fail."""
    stress = stress_module()
    r = stress.run_batch(1384942308, 20)
    assert r["kind"] == "uncertain" and r["cases"] == 20
    assert r["violations"] == 0 and r["excess"] == 0.0
    assert not r["nominal_inside"] and not r["nominal_ordered"]
    assert 1e-4 < r["nominal_excess"] < 1e-3  # m/s (4.3e-4 measured)
    assert not stress.fails(r)
    assert stress.fails({**r, "nominal_ordered": True})
    assert stress.fails({**r, "violations": 1})
