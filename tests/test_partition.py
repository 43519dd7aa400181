"""Tests of fuzzyship.partition: fewest, uniform and rule-node partitions of a speed range."""

from __future__ import annotations

import importlib
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from fuzzyship import (
    ParameterError,
    PowerLaw,
    TabulatedResistance,
    linearize,
    partition,
    rule_nodes,
    uniform_partition,
)
from fuzzyship.partition import reach

# ``fuzzyship.partition`` the attribute is the function; the module is reached by name
partition_module = importlib.import_module("fuzzyship.partition")

QUADRATIC = PowerLaw(1.0, 2.0)

# (curve, lower, upper, tolerance): power laws of several exponents and tolerances
CASES = {
    "y**2 [0.5, 4] 0.1": (QUADRATIC, 0.5, 4.0, 0.1),
    "y**2 [1, 4] 0.05": (QUADRATIC, 1.0, 4.0, 0.05),
    "y**2 [1.2, 4] 1/6 (paper)": (QUADRATIC, 1.2, 4.0, 1.0 / 6.0),
    "u**0.3 [0.2, 3] 0.1": (PowerLaw(1.0, 0.3), 0.2, 3.0, 0.1),
    "u**0.5 [0.5, 4] 0.05": (PowerLaw(1.0, 0.5), 0.5, 4.0, 0.05),
    "u**0.8 [0.1, 5] 0.05": (PowerLaw(1.0, 0.8), 0.1, 5.0, 0.05),
    "u**1.5 [0.5, 4] 0.03": (PowerLaw(1.0, 1.5), 0.5, 4.0, 0.03),
    "2.5 u**3.5 [0.5, 4] 0.1": (PowerLaw(2.5, 3.5), 0.5, 4.0, 0.1),
    "2.5 u**3.5 [0.5, 4] 0.2": (PowerLaw(2.5, 3.5), 0.5, 4.0, 0.2),
}

OTHER_CURVES = {
    "hump table": (
        TabulatedResistance([0.0, 1.0, 2.0, 3.0, 4.0, 5.0], [0.0, 5.0, 6.0, 6.5, 12.0, 30.0]),
        0.0,
        5.0,
        0.05,
    ),
    "u**2 + 3 sin u + 10 u": (lambda u: u**2 + 3 * np.sin(u) + 10 * u, 0.0, 6.0, 0.01),
    "power law across zero": (PowerLaw(1.0, 2.0), -2.0, 3.0, 0.05),
}

ALL_CASES = {**CASES, **OTHER_CURVES}


def band(curve, u_a, u_b):
    return linearize(curve, u_a, u_b).speed_band


def bands(curve, points):
    return np.array([band(curve, points[k], points[k + 1]) for k in range(len(points) - 1)])


def fewest_intervals(feasible: np.ndarray) -> int:
    """Shortest path 0 -> N-1 in the DAG whose edge i -> j (i < j) is ``feasible[i, j]``."""
    n = len(feasible)
    count = np.full(n, np.inf)
    count[0] = 0
    for j in range(1, n):
        ok = feasible[:j, j]
        if ok.any():
            count[j] = count[:j][ok].min() + 1
    return count[-1]


def band_matrix(curve, grid):
    """``m[i, j]`` = speed band of ``[grid[i], grid[j]]`` for i < j (inf elsewhere)."""
    n = len(grid)
    m = np.full((n, n), np.inf)
    for i in range(n):
        for j in range(i + 1, n):
            m[i, j] = band(curve, grid[i], grid[j])
    return m


@pytest.mark.parametrize("case", ALL_CASES.values(), ids=ALL_CASES.keys())
def test_partition_covers_the_range_within_tolerance(case):
    curve, lower, upper, tol = case
    p = partition(curve, lower, upper, tol)
    assert p[0] == lower and p[-1] == upper
    assert np.all(np.diff(p) > 0)
    assert np.all(bands(curve, p) <= tol)


@pytest.mark.parametrize("case", ALL_CASES.values(), ids=ALL_CASES.keys())
def test_partition_is_greedy_farthest_reach(case):
    curve, lower, upper, tol = case
    p = partition(curve, lower, upper, tol)
    # every sub-interval but the last is as long as the tolerance allows
    for k in range(len(p) - 2):
        assert band(curve, p[k], p[k + 1]) == pytest.approx(tol, rel=1e-9)
        assert band(curve, p[k], p[k + 1] + 1e-9 * (upper - lower)) > tol


@pytest.mark.parametrize("case", CASES.values(), ids=CASES.keys())
def test_partition_is_minimal_against_exhaustive_search(case):
    """No partition with fewer sub-intervals meets the tolerance.

    ``m[i, j]`` holds the band of every grid interval. Two shortest-path searches:

    * *grid*: breakpoints on the grid only. Every such partition is a candidate, so
      the fewest feasible one must have at least as many sub-intervals as the greedy.
    * *relaxed*: a lower bound for any partition at all. A breakpoint ``q`` between
      ``G[i]`` and ``G[i+1]`` followed by one between ``G[j]`` and ``G[j+1]`` spans
      ``[G[i+1], G[j]]``, so that inner grid interval must be feasible (bands grow
      under inclusion, see the test below). Equality with the greedy count proves
      that count is the minimum, to within the premise.
    """
    curve, lower, upper, tol = case
    p = partition(curve, lower, upper, tol)
    greedy = len(p) - 1

    grid = np.linspace(lower, upper, 161)
    m = band_matrix(curve, grid)
    on_grid = fewest_intervals(m <= tol)
    assert on_grid >= greedy

    n = len(grid)
    relaxed = np.zeros((n, n), dtype=bool)
    for i in range(n - 1):
        relaxed[i, i + 1] = True
        relaxed[i, i + 2 :] = m[i + 1, i + 2 :] <= tol
    assert fewest_intervals(relaxed) == greedy

    # sanity: on a grid holding the greedy breakpoints the exhaustive search finds them
    with_greedy = np.union1d(grid, p)
    assert fewest_intervals(band_matrix(curve, with_greedy) <= tol) == greedy


@pytest.mark.parametrize("exponent", [0.3, 0.5, 0.8, 1.5, 2.0, 3.0, 3.5])
@pytest.mark.parametrize("span", [(0.0, 5.0), (-3.0, 4.0)], ids=["ahead", "across zero"])
def test_band_grows_under_inclusion(exponent, span):
    """The premise of the minimality proof in partition.py, sampled."""
    curve = PowerLaw(1.3, exponent)
    rng = np.random.default_rng(20130269)
    for _ in range(300):
        x = np.sort(rng.uniform(*span, size=4))
        if np.any(np.diff(x) <= 0):
            continue
        outer = band(curve, x[0], x[3])
        for inner in (band(curve, x[1], x[2]), band(curve, x[0], x[2]), band(curve, x[1], x[3])):
            assert inner <= outer * (1 + 1e-12) + 1e-15, x
    # and along a growing right end, which reach()'s bisection relies on
    right = np.linspace(span[0] + 0.01, span[1], 400)
    grow = [band(curve, span[0], u) for u in right]
    assert np.all(np.diff(grow) >= -1e-15)


def test_whole_range_within_tolerance_is_one_interval():
    assert_allclose(partition(QUADRATIC, 1.0, 4.0, 0.45), [1.0, 4.0])
    assert_allclose(partition(PowerLaw(2.0, 1.0), -3.0, 9.0, 1e-12), [-3.0, 9.0])  # a line


def test_paper_sub_intervals_are_not_fewer_than_greedy():
    # (2.10): the paper splits [1.2, 4] into [1.2, 2] and [2, 4]; bands 0.05 and 1/6
    paper = np.array([1.2, 2.0, 4.0])
    assert np.all(bands(QUADRATIC, paper) <= 1.0 / 6.0 + 1e-15)
    assert len(partition(QUADRATIC, 1.2, 4.0, 1.0 / 6.0)) == len(paper)


def test_reach():
    u_end = reach(QUADRATIC, 1.0, 4.0, 0.1)
    assert band(QUADRATIC, 1.0, u_end) == pytest.approx(0.1, rel=1e-12)
    # closed form for y**2: (u - 1)**2 / (4 (u + 1)) = 0.1, i.e. u**2 - 2.4 u + 0.6 = 0
    assert u_end == pytest.approx(1.2 + math.sqrt(1.2**2 - 0.6), rel=1e-12)
    assert reach(QUADRATIC, 1.0, 4.0, 0.5) == 4.0


def test_reach_without_any_feasible_interval(monkeypatch):
    # For an increasing R the band of [u, u + w] is <= 2 w, and round-off makes it 0
    # for tiny w, so no real curve gets here; a stub band that never shrinks does.
    monkeypatch.setattr(partition_module, "_band", lambda curve, u_a, u_b: 1.0)
    with pytest.raises(
        ParameterError, match=r"no interval starting at 1.0 m/s meets tolerance 0.5 m/s"
    ):
        reach(QUADRATIC, 1.0, 4.0, 0.5)


# --- uniform_partition ------------------------------------------------------------------


@pytest.mark.parametrize("case", ALL_CASES.values(), ids=ALL_CASES.keys())
def test_uniform_partition_meets_tolerance_and_is_never_fewer(case):
    curve, lower, upper, tol = case
    u = uniform_partition(curve, lower, upper, tol)
    assert u[0] == lower and u[-1] == upper
    widths = np.diff(u)
    assert_allclose(widths, widths[0], rtol=1e-12)
    assert np.all(bands(curve, u) <= tol)
    assert len(u) >= len(partition(curve, lower, upper, tol))
    # and it is the fewest equal-width intervals
    n = len(u) - 1
    if n > 1:
        assert np.any(bands(curve, np.linspace(lower, upper, n)) > tol)


def test_uniform_needs_more_intervals_somewhere():
    curve, lower, upper, tol = CASES["y**2 [0.5, 4] 0.1"]
    assert len(uniform_partition(curve, lower, upper, tol)) > len(
        partition(curve, lower, upper, tol)
    )


def test_uniform_partition_by_count():
    assert_allclose(uniform_partition(QUADRATIC, 1.0, 4.0, count=3), [1.0, 2.0, 3.0, 4.0])
    assert_allclose(uniform_partition(QUADRATIC, 1.0, 4.0, count=np.int64(1)), [1.0, 4.0])


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({}, r"give exactly one of tolerance and count"),
        ({"tolerance": 0.1, "count": 2}, r"give exactly one of tolerance and count"),
        ({"count": 0}, r"count must be an integer >= 1, got 0"),
        ({"count": 2.5}, r"count must be an integer >= 1, got 2.5"),
        ({"count": True}, r"count must be an integer >= 1, got True"),
        ({"tolerance": -0.1}, r"tolerance must be finite and > 0, got -0.1"),
    ],
)
def test_uniform_partition_errors(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        uniform_partition(QUADRATIC, 1.0, 4.0, **kwargs)


# --- rule_nodes -------------------------------------------------------------------------


@pytest.mark.parametrize("case", ALL_CASES.values(), ids=ALL_CASES.keys())
def test_rule_windows_meet_tolerance(case):
    curve, lower, upper, tol = case
    p = rule_nodes(curve, lower, upper, tol)
    assert p[0] == lower and p[-1] == upper
    assert np.all(np.diff(p) > 0)
    n = len(p)
    for k in range(n):
        # support of the hat trimf(p[k-1], p[k], p[k+1]), cut at the ends of the range
        window = p[max(k - 1, 0)], p[min(k + 1, n - 1)]
        assert band(curve, *window) <= tol, f"node {k}: window {window}"
    # every other node is a feasible partition, so rules cost about twice the intervals
    assert n >= 2 * (len(partition(curve, lower, upper, tol)) - 1)


def test_rule_nodes_single_rule():
    assert_allclose(rule_nodes(QUADRATIC, 1.0, 4.0, 0.5), [1.0, 4.0])


# --- errors -----------------------------------------------------------------------------

FUNCTIONS = [partition, uniform_partition, rule_nodes]


@pytest.mark.parametrize("function", FUNCTIONS)
@pytest.mark.parametrize(
    "tolerance, match",
    [
        (0.0, r"tolerance must be finite and > 0, got 0.0"),
        (-0.1, r"tolerance must be finite and > 0, got -0.1"),
        (math.nan, r"tolerance must be finite and > 0, got nan"),
        (math.inf, r"tolerance must be finite and > 0, got inf"),
        ("0.1", r"tolerance must be a real number, got '0.1' of type str"),
        (True, r"tolerance must be a real number, got True"),
    ],
)
def test_bad_tolerance(function, tolerance, match):
    with pytest.raises(ParameterError, match=match):
        function(QUADRATIC, 1.0, 4.0, tolerance)


@pytest.mark.parametrize("function", FUNCTIONS)
@pytest.mark.parametrize(
    "lower, upper, match",
    [
        (4.0, 1.0, r"lower must be < upper, got lower=4.0, upper=1.0 \[m/s\]"),
        (2.0, 2.0, r"lower must be < upper, got lower=2.0, upper=2.0"),
        (math.nan, 4.0, r"lower must be finite, got nan"),
        (1.0, math.inf, r"upper must be finite, got inf"),
        (None, 4.0, r"lower must be a real number or array of numbers, got None"),
    ],
)
def test_bad_range(function, lower, upper, match):
    with pytest.raises(ParameterError, match=match):
        function(QUADRATIC, lower, upper, 0.1)


@pytest.mark.parametrize("function, what", [(partition, "sub-intervals"), (rule_nodes, "rules")])
def test_too_many_intervals(monkeypatch, function, what):
    monkeypatch.setattr(partition_module, "MAX_INTERVALS", 3)
    with pytest.raises(
        ParameterError, match=rf"tolerance 0.001 m/s needs more than 3 {what} on \[1.0, 4.0\]"
    ):
        function(QUADRATIC, 1.0, 4.0, 1e-3)


def test_uniform_too_many_intervals(monkeypatch):
    monkeypatch.setattr(partition_module, "MAX_INTERVALS", 3)
    with pytest.raises(ParameterError, match=r"tolerance 0.001 m/s needs more than 3 intervals"):
        uniform_partition(QUADRATIC, 1.0, 4.0, 1e-3)


@pytest.mark.parametrize("name", ["partition", "linearize", "tune", "simulate"])
def test_modules_are_not_hidden_by_their_functions(name):
    import importlib

    import fuzzyship as fs

    module = importlib.import_module(f"fuzzyship.{name}")
    assert getattr(fs, name) is module          # the module keeps its name ...
    assert callable(module)                     # ... and calls its function
    assert getattr(module, name).__name__ == name


def test_calling_the_module_is_calling_the_function():
    import fuzzyship as fs

    curve = fs.PowerLaw(2.0, 2.3)
    assert np.array_equal(fs.partition(curve, 0.0, 5.0, 0.05),
                          fs.partition.partition(curve, 0.0, 5.0, 0.05))
    assert fs.linearize(curve, 1.0, 2.0) == fs.linearize.linearize(curve, 1.0, 2.0)


def test_staggered_draft_takes_a_replacement_reach():
    # the tuner passes a memoised reach; the draft must be the one rule_nodes repairs
    from fuzzyship.partition import repair_nodes, staggered_draft

    curve = PowerLaw(800.0, 2.0)
    calls = []

    def counting(start, top):
        calls.append(start)
        return reach(curve, start, top, 0.05)

    draft = staggered_draft(curve, 0.0, 15.0, 0.05, reach_from=counting)
    assert calls and calls[0] == 0.0
    assert_allclose(draft, staggered_draft(curve, 0.0, 15.0, 0.05), rtol=0, atol=0)
    assert_allclose(repair_nodes(curve, draft, 0.05), rule_nodes(curve, 0.0, 15.0, 0.05))


def test_a_loose_derivative_bound_that_leaves_no_room_says_so():
    # a new user's report: an honest but loose bound L made the model fail to build with
    # only "no interval ... meets tolerance"; the certificate's widening is the cause
    import fuzzyship as fs

    regimes = [fs.Regime("a", fs.Membership("trapmf", (0, 0, 3, 6))),
               fs.Regime("b", fs.Membership("trapmf", (3, 6, 10, 10)))]

    def build(bound):
        return fs.SurgeModel(
            mass=500.0, curve=fs.CallableResistance(lambda u: 100 * u * np.abs(u),
                                                    domain=(0, 10), derivative_bound=bound),
            speed_range=(0, 10), tolerance=0.05, regimes=regimes)

    with pytest.raises(ParameterError, match=r"meets tolerance 0\.05 m/s; the curve's "
                                             r"derivative bound \(400000 N s/m.*callable"):
        build(4e5)
    assert build(2e3).certified  # |R'| <= 2,000 N s/m on [0, 10] m/s: a tight bound builds
