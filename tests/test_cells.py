"""Well-conditioned cells and certified lines (issue 13, items 2c and 3).

* Rule nodes are never closer than ``partition.min_cell_width`` (1e-9 of the
  regime's interval): automatic ones are merged, given ones refused.
* ``resistance_bounds`` holds to 1e-12 of the force scale on dense grids, for power
  laws (exponents below, near and above 1), polynomials, tables with near-flat
  stretches and near-duplicate speeds, and callables with a derivative bound.
* A callable with a feature narrower than the line search's sample spacing is missed
  without a derivative bound (and the curve says ``certified = False``); with one the
  lines hold and so do the steady speed bounds.
"""

from __future__ import annotations

import numpy as np
import pytest

from fuzzyship import partition
from fuzzyship.curves import (
    CallableResistance,
    PolynomialResistance,
    PowerLaw,
    TabulatedResistance,
    certified_extrema,
)
from fuzzyship.errors import ParameterError
from fuzzyship.linearize import linearize
from fuzzyship.membership import Membership
from fuzzyship.model import Regime, SurgeModel

RTOL = 1e-12  # of the force scale max |R| on the range


def regimes(lo, hi, shape="trapmf"):
    w = hi - lo
    if shape == "gaussmf":
        return [Regime("slow", Membership("gaussmf", (lo, 0.4 * w))),
                Regime("fast", Membership("gaussmf", (hi, 0.4 * w)))]
    return [Regime("slow", Membership("trapmf", (lo, lo, lo + 0.4 * w, lo + 0.6 * w))),
            Regime("fast", Membership("trapmf", (lo + 0.4 * w, lo + 0.6 * w, hi, hi)))]


def dense(model, n=100_001):
    """A dense grid of the range plus 51 points across each of the 20 narrowest cells."""
    lo, hi = model.speed_range
    pts = [np.linspace(lo, hi, n), model.table.kinks]
    for nodes in model.table.nodes:
        h = np.diff(nodes)
        for j in np.argsort(h)[:20]:
            pts.append(nodes[j] + h[j] * np.linspace(0.0, 1.0, 51))
    return np.unique(np.clip(np.concatenate(pts), lo, hi))


def worst_violation(model, u=None) -> float:
    """``max(R_lo - R, R - R_hi)`` over ``u``, relative to the force scale (<= 0: held)."""
    u = dense(model) if u is None else u
    r = model.curve(u)
    low, up = model.resistance_bounds(u)
    return max(float(np.max(low - r)), float(np.max(r - up))) / float(np.max(np.abs(r)))


def min_cell(model) -> float:
    """The narrowest cell of any regime, relative to that regime's interval."""
    return min(float(np.min(np.diff(x)) / (x[-1] - x[0])) for x in model.table.nodes)


# -- minimum cell width ----------------------------------------------------------------


def test_merge_close_keeps_ends_and_drops_near_duplicates():
    nodes = np.array([0.0, 1.0, 1.0 + 1e-12, 2.0, 3.0 - 1e-13, 3.0])
    assert partition._merge_close(nodes, 1e-9).tolist() == [0.0, 1.0, 2.0, 3.0]
    assert partition.min_cell_width(0.0, 10.0) == pytest.approx(1e-8)
    # far from zero the floor is a few ulps, never below the spacing of floats there
    assert partition.min_cell_width(1e8, 1e8 + 1e-3) >= 64 * np.spacing(1e8 + 1e-3)


def test_repair_merges_near_duplicate_drafts_and_still_meets_the_tolerance():
    curve = PowerLaw(1.0, 2.0)
    draft = [0.0, 0.5, 1.0, 1.0 + 6e-11, 1.5, 2.0, 2.5, 3.0]
    nodes = partition.repair_nodes(curve, draft, 0.3)
    assert np.min(np.diff(nodes)) >= partition.min_cell_width(0.0, 3.0)
    bands = [linearize(curve, nodes[max(k - 1, 0)], nodes[min(k + 1, len(nodes) - 1)]
                       ).speed_band for k in range(len(nodes))]
    assert max(bands) <= 0.3


def test_given_nodes_closer_than_the_minimum_are_refused_with_their_key():
    nodes = (0.0, 2.0, 2.0 + 1e-10, 4.0, 6.0)
    with pytest.raises(ParameterError, match=r"closer than .* drop one of them") as err:
        SurgeModel(mass=1.0, curve=PowerLaw(1.0, 2.0), speed_range=(0.0, 6.0), tolerance=5.0,
                   regimes=[Regime("all", Membership("trapmf", (0, 0, 6, 6)), nodes)])
    assert err.value.key == "regimes[0].nodes"


def test_a_required_node_at_zero_starts_the_reach_on_both_sides():
    """0 is a node, and the windows beside it are even: reached from 0, not inserted."""
    nodes = partition.rule_nodes(PowerLaw(1.0, 2.0), -3.0, 8.0, 0.05, include=(0.0,))
    assert 0.0 in nodes.tolist()
    k = nodes.tolist().index(0.0)
    assert nodes[k + 1] == pytest.approx(-nodes[k - 1], rel=1e-9)  # odd R: mirror images
    assert partition.rule_nodes(PowerLaw(1.0, 2.0), 0.0, 8.0, 0.05, include=(0.0,))[0] == 0.0


# -- resistance_bounds to 1e-12 on every curve kind --------------------------------------


@pytest.mark.parametrize("exponent", [0.5, 0.9, 0.999, 1.0, 1.001, 1.1, 2.0, 3.5])
@pytest.mark.parametrize("speed_range", [(0.0, 10.0), (-3.0, 10.0), (0.5, 20.0)])
def test_power_laws_are_enclosed(exponent, speed_range):
    lo, hi = speed_range
    for shape in ("trapmf", "gaussmf"):
        m = SurgeModel(mass=1e4, curve=PowerLaw(100.0, exponent), speed_range=speed_range,
                       tolerance=0.005 * (hi - lo), regimes=regimes(lo, hi, shape))
        assert m.certified
        assert worst_violation(m) <= RTOL, (exponent, speed_range, shape)


@pytest.mark.parametrize("coefficients", [(0.7225, 1.3274, 5.8664), (0.0, 0.1, 1e-16),
                                          (5.0,), (0.0, 0.0, 2.0), (1.0, 0.0, 0.0, 0.3)])
@pytest.mark.parametrize("speed_range", [(0.0, 1.0), (-0.3, 1.0)])
def test_polynomials_are_enclosed(coefficients, speed_range):
    for shape in ("trapmf", "gaussmf"):
        m = SurgeModel(mass=1.0, curve=PolynomialResistance(coefficients),
                       speed_range=speed_range, tolerance=0.003,
                       regimes=regimes(*speed_range, shape))
        assert m.certified
        assert worst_violation(m) <= RTOL


def flat_tables(count=24, seed=7):
    """Tables with near-flat stretches (increments down to e**-12 of the others), a third
    of them with a near-duplicate speed (1e-9 to 1e-5 m/s from a neighbour)."""
    rng = np.random.default_rng(seed)
    out = []
    for trial in range(count):
        k = int(rng.integers(4, 12))
        speed = np.sort(rng.uniform(0.0, 10.0, k))
        speed[0], speed[-1] = 0.0, 10.0
        if trial % 3 == 0:
            i = int(rng.integers(1, k - 1))
            speed = np.sort(np.append(speed, speed[i] + 10 ** rng.uniform(-9, -5)))
        speed = np.unique(speed)
        steps = np.exp(rng.uniform(-12.0, 1.0, len(speed) - 1))
        force = np.concatenate([[0.0], np.cumsum(steps)]) * 10 ** rng.uniform(0, 4)
        out.append((TabulatedResistance(speed, force), 10 ** rng.uniform(-2.5, -0.5)))
    return out


@pytest.mark.parametrize("shape", ["trapmf", "gaussmf"])
def test_tables_with_flat_stretches_and_near_duplicate_speeds_are_enclosed(shape):
    built = 0
    for curve, tol in flat_tables():
        try:
            m = SurgeModel(mass=1e3, curve=curve, speed_range=(0.0, 10.0), tolerance=tol,
                           regimes=regimes(0.0, 10.0, shape))
        except ParameterError:
            continue  # a tolerance no nodes can meet on so steep a step: refused, not wrong
        built += 1
        assert m.certified
        assert min_cell(m) >= partition.MIN_CELL_FRACTION * 0.999
        assert worst_violation(m) <= RTOL, curve
    assert built >= 12


def test_callables_with_a_derivative_bound_are_enclosed():
    def r(u):
        return 50.0 * u * np.abs(u) + 3.0 * np.sin(4.0 * u) + 12.0 * u

    bound = 2 * 50.0 * 6.0 + 12.0 + 12.0  # |R'| <= 100 |u| + 12 + 12 on [-2, 6]
    m = SurgeModel(mass=1e3, curve=CallableResistance(r, derivative_bound=bound),
                   speed_range=(-2.0, 6.0), tolerance=0.05, regimes=regimes(-2.0, 6.0))
    assert m.certified
    assert worst_violation(m) <= RTOL


def test_a_derivative_bound_given_per_interval():
    def r(u):
        return 10.0 * u ** 3

    curve = CallableResistance(r, derivative_bound=lambda a, b: 30.0 * max(a * a, b * b),
                               domain=(0.0, 5.0))
    m = SurgeModel(mass=1.0, curve=curve, speed_range=(0.0, 5.0), tolerance=0.05,
                   regimes=regimes(0.0, 5.0))
    assert m.certified and worst_violation(m) <= RTOL


def test_a_wrong_derivative_bound_is_caught():
    curve = CallableResistance(lambda u: 10.0 * u * np.abs(u), derivative_bound=1.0)
    with pytest.raises(ParameterError, match=r"derivative_bound 1\.0 N s/m is not a bound"):
        linearize(curve, 0.0, 4.0)
    with pytest.raises(ParameterError, match="derivative_bound must be finite and > 0"):
        CallableResistance(lambda u: u, derivative_bound=-1.0)


# -- a narrow feature between the samples of the line search -----------------------------

SPACING = 1e-3  # the line search's sample spacing [m/s] on the rule's window [0, 2.048]
TOUCH = 1.024  # where the rule's lower line touches 100 u|u| (a sample)
# midway between two samples, and outside the bracket [TOUCH -+ SPACING] that the search
# polishes around its best sample
DIP_AT = TOUCH + 1.5 * SPACING
DIP, HALF_WIDTH = 0.02, 0.2 * SPACING  # depth [N] and half-width [m/s]: slope 100 N s/m


def dipped(u):
    """100 u|u| with a narrow triangular dip near the touch point, where R_lo ~ R."""
    u = np.asarray(u, dtype=float)
    return 100.0 * u * np.abs(u) - DIP * np.maximum(0.0, 1.0 - np.abs(u - DIP_AT) / HALF_WIDTH)


def dipped_model(bound):
    # one rule on [0, 2.048] m/s (its band, 0.512 m/s, meets the tolerance): weight 1, so
    # its lower line is R_lo itself
    return SurgeModel(mass=1.0, curve=CallableResistance(dipped, derivative_bound=bound),
                      speed_range=(0.0, 2 * TOUCH), tolerance=1.0,
                      regimes=[Regime("all", Membership("trapmf", (0, 0, 2 * TOUCH, 2 * TOUCH)))])


def test_without_a_bound_a_narrow_feature_is_missed_and_the_model_says_so():
    m = dipped_model(None)
    assert not m.curve.certified and not m.certified
    u = DIP_AT + np.linspace(-HALF_WIDTH, HALF_WIDTH, 2001)
    low, _ = m.resistance_bounds(u)
    assert np.max(low - dipped(u)) > 1e-3  # R_lo cuts R: the dip was never sampled
    thrust = float(dipped(DIP_AT))
    assert m.equilibrium_speed(thrust, "upper_bound") < DIP_AT - 1e-6  # the speed bound fails


def test_with_a_derivative_bound_the_lines_and_the_speed_bounds_hold():
    bound = 200.0 * 2 * TOUCH + DIP / HALF_WIDTH
    m = dipped_model(bound)
    assert m.curve.certified and m.certified
    u = np.concatenate([dense(m), DIP_AT + np.linspace(-2 * HALF_WIDTH, 2 * HALF_WIDTH, 4001)])
    assert worst_violation(m, np.unique(u)) <= RTOL
    # the exact steady speed at the dip's bottom lies between the bounds' steady speeds
    thrust = float(dipped(DIP_AT))
    assert (m.equilibrium_speed(thrust, "lower_bound") <= DIP_AT
            <= m.equilibrium_speed(thrust, "upper_bound"))


def test_certified_extrema_bound_the_samples_and_are_exact_for_a_line():
    curve = CallableResistance(lambda u: 3.0 * u + 1.0)
    ext = certified_extrema(curve, 0.0, 2.0, 3.0, 3.0, np.linspace(0.0, 2.0, 5))
    assert ext.max == pytest.approx(1.0, abs=1e-13) and ext.min == pytest.approx(1.0, abs=1e-13)
    ext = certified_extrema(curve, 0.0, 2.0, 1.0, 3.0, np.linspace(0.0, 2.0, 5))
    assert ext.max >= 7.0 - 2.0 and ext.min <= 1.0  # g = 2u + 1 on [0, 2]
