"""Tests of fuzzyship.tune: objectives, guarantees after tuning, free parameters, files."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from fuzzyship import ParameterError
from fuzzyship.cli import main
from fuzzyship.config import KNOT, load, load_model
from fuzzyship.curves import PowerLaw
from fuzzyship.manoeuvres import Manoeuvre, standard_manoeuvres
from fuzzyship.membership import Membership
from fuzzyship.model import Regime, SurgeModel
from fuzzyship.simulate import nominal_only
from fuzzyship.tune import (
    MIN_GAIN,
    ROUND_RTOL,
    FreeParameters,
    default_bounds,
    default_free,
    nominal_response,
    objective_function,
    regime_overlaps,
    tune,
)

# ``fuzzyship.tune`` the attribute is the function (re-exported by the package)
tune_module = sys.modules["fuzzyship.tune"]

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
FAST = {"steps": 41, "maxiter": 2, "max_evaluations": 60}  # keeps every tuning test quick


def small_model(nodes=None, tolerance=0.2) -> SurgeModel:
    """Two trapezoidal regimes over [0, 10] m/s and a quadratic hull: cheap to build."""
    return SurgeModel(
        mass=1000.0, added_mass=100.0, curve=PowerLaw(50.0, 2.0), speed_range=(0.0, 10.0),
        tolerance=tolerance, name="small",
        regimes=[Regime("slow", Membership("trapmf", (0.0, 0.0, 4.0, 6.0)), nodes=nodes),
                 Regime("fast", Membership("trapmf", (4.0, 6.0, 10.0, 10.0)))],
    )


SMALL_FREE = [FreeParameters("slow", (2, 3), ((3.0, 5.5), (5.5, 8.0))),
              FreeParameters("fast", (0, 1), ((3.0, 5.5), (5.5, 8.0)))]


def assert_guarantees(model: SurgeModel) -> None:
    """Every promise a tuned model must keep."""
    lo, hi = model.speed_range
    u = np.unique(np.concatenate([np.linspace(lo, hi, 4001),
                                  *[model.regime_nodes(r.name) for r in model.regimes]]))
    # memberships valid (rebuilding them validates), values in [0, 1]
    for r in model.regimes:
        assert Membership(r.membership.shape, r.membership.params) == r.membership
        mu = r.membership(u)
        assert np.all((mu >= 0) & (mu <= 1))
    # weights sum to one on the whole range
    assert_allclose(model.regime_weights(u).sum(axis=0), 1.0, rtol=1e-12)
    assert_allclose(model.rule_weights(u).sum(axis=0), 1.0, rtol=1e-12)
    # each rule's weight is zero outside its linearization interval
    for rule in model.rules:
        a, b = rule.interval
        fires = rule.weight(u) > 0
        assert np.all((u[fires] >= a - 1e-12) & (u[fires] <= b + 1e-12)), rule
        assert rule.speed_band <= model.tolerance * (1 + 1e-9)
    # the blended lines enclose the curve
    r_lo, r_hi = model.resistance_bounds(u)
    exact = model.curve(u)
    slack = 1e-9 * np.max(np.abs(exact))
    assert np.all(r_lo <= exact + slack) and np.all(exact <= r_hi + slack)


def params(model, name):
    return next(r for r in model.regimes if r.name == name).membership.params


# --- the objectives ------------------------------------------------------------------------


def test_resistance_objective_is_the_worst_nominal_error():
    model = small_model()
    f = objective_function(model, "resistance")
    grid = np.linspace(0.0, 10.0, 2001)
    # the nominal is exact at the rule nodes; the worst error sits inside a cell, which
    # the objective samples and refines, so it sees more than any fixed grid
    assert f(model) >= np.max(np.abs(model.resistance(grid) - model.curve(grid)))
    dense = np.linspace(0.0, 10.0, 200_001)
    worst_dense = np.max(np.abs(model.resistance(dense) - model.curve(dense)))
    assert worst_dense * (1 - 1e-9) <= f(model) <= worst_dense * (1 + 1e-6)


def test_speed_objective_matches_the_simulator():
    """The tuner's runs are the simulator's, and its references the exact solver's."""
    loaded = load(CONFIGS / "container_ship.yaml")
    model = loaded.model
    f = objective_function(model, "speed", manoeuvres=loaded.manoeuvres, steps=101)
    worst = 0.0
    for case, man in zip(f.cases, loaded.manoeuvres, strict=True):
        fast = nominal_response(model, case)
        general = nominal_only(model, t=case.t, u0=man.u0, shaft_speed=man.programme(case.t))
        # the same engine: corners given as a Programme or as samples on the grid
        assert np.max(np.abs(fast - general)) < 1e-8
        exact = model.simulate(t=case.t, u0=man.u0, shaft_speed=man.programme(case.t),
                               reference=True).reference
        assert_allclose(case.reference, exact, atol=1e-8)
        worst = max(worst, np.max(np.abs(general - exact)))
    assert f(model) == pytest.approx(worst, rel=1e-2)


def test_speed_objective_thrust_manoeuvres_and_standard_set():
    model = small_model()
    f = objective_function(model, "speed", steps=41)
    assert [c.name for c in f.cases] == [m.name for m in standard_manoeuvres(model)]
    push = Manoeuvre("push", "thrust", (0.0, 5.0), (800.0, 2500.0), 1.0, 20.0)
    g = objective_function(model, "speed", manoeuvres=[push], steps=41)
    (case,) = g.cases
    assert 5.0 in case.t  # corners are on the grid
    general = nominal_only(model, t=case.t, u0=1.0, thrust=push.programme(case.t))
    assert np.max(np.abs(nominal_response(model, case) - general)) < 1e-8
    assert 0 < g(model) < 0.2


def test_memoised_nodes_equal_rule_nodes():
    for model in (small_model(), load_model(CONFIGS / "cybership2.yaml")):
        space = tune_module._Space(model, [], True)
        for r in model.regimes:
            lo, hi = model.speed_range
            a, b = max(r.membership.support[0], lo), min(r.membership.support[1], hi)
            # the tuner's memoised construction gives the model's own nodes
            assert_allclose(space._rule_nodes(a, b), model.regime_nodes(r.name), atol=1e-12)


# --- tuning: never worse, every guarantee kept ---------------------------------------------


@pytest.mark.parametrize("objective", ["resistance", "speed"])
def test_tuning_improves_and_keeps_guarantees(objective):
    model = small_model()
    tuned, report = tune(model, objective, free=SMALL_FREE, **FAST)
    assert report.after <= report.before
    assert report.after < report.before  # there is something to gain on this model
    assert report.objective == objective
    assert report.unit == ("N" if objective == "resistance" else "m/s")
    assert report.model_before is model and report.model_after is tuned
    assert 0 < report.evaluations <= FAST["max_evaluations"]
    assert report.after == pytest.approx(objective_function(model, objective, steps=41)(tuned))
    assert_guarantees(tuned)


@pytest.mark.parametrize("objective", ["resistance", "speed"])
def test_free_parameters_and_bounds_are_respected(objective):
    model = small_model()
    tuned, report = tune(model, objective, free=SMALL_FREE, **FAST)
    for spec in SMALL_FREE:
        before, after = params(model, spec.regime), params(tuned, spec.regime)
        for i in range(len(before)):
            if i not in spec.free:
                assert after[i] == before[i]  # bit for bit
        for idx, (lo, hi) in zip(spec.free, spec.bounds, strict=True):
            assert lo <= after[idx] <= hi
    assert report.parameters_before["slow"] == list(params(model, "slow"))
    assert report.parameters_after["fast"] == list(params(tuned, "fast"))


def test_only_listed_regimes_move():
    model = small_model()
    tuned, _ = tune(model, "resistance", free=[FreeParameters("fast", (0,), ((3.0, 5.9),))],
                    **FAST)
    assert params(tuned, "slow") == params(model, "slow")
    assert params(tuned, "fast")[1:] == params(model, "fast")[1:]


def test_by_default_only_corners_in_the_overlap_move():
    model = small_model()
    assert regime_overlaps(model) == [("slow", "fast", 4.0, 6.0)]
    assert default_free(model) == [FreeParameters("slow", (2, 3), ((4.0, 6.0), (4.0, 6.0))),
                                   FreeParameters("fast", (0, 1), ((4.0, 6.0), (4.0, 6.0)))]
    tuned, report = tune(model, "resistance", maxiter=2, max_evaluations=150)
    assert report.after <= report.before
    assert_guarantees(tuned)
    assert params(tuned, "slow")[:2] == (0.0, 0.0) and params(tuned, "fast")[2:] == (10.0, 10.0)
    for name, idx in (("slow", (2, 3)), ("fast", (0, 1))):
        assert all(4.0 <= params(tuned, name)[i] <= 6.0 for i in idx)


def test_tuning_keeps_each_regimes_meaning_on_a_fast_boat():
    """Issue 12, item 3: on a 15 m/s boat without tune keys 'manoeuvring' moved up to
    13.6 m/s. By default only the corners in the overlap [4, 7] m/s may move."""
    boat = SurgeModel(
        mass=2e5, curve=PowerLaw(400.0, 2.2), speed_range=(0.0, 15.0), tolerance=0.05,
        regimes=[Regime("manoeuvring", Membership("trapmf", (0.0, 0.0, 4.0, 7.0))),
                 Regime("sea", Membership("trapmf", (4.0, 7.0, 15.0, 15.0)))])
    tuned, report = tune(boat, "resistance", maxiter=5)
    man, sea = params(tuned, "manoeuvring"), params(tuned, "sea")
    assert man[:2] == (0.0, 0.0) and sea[2:] == (15.0, 15.0)  # the pure regimes stay
    assert all(4.0 <= p <= 7.0 for p in (*man[2:], *sea[:2]))  # within the overlap
    # the regimes keep their order: manoeuvring rules below sea rules at both ends
    assert tuned.dominant_regime(1.0) == "manoeuvring" and tuned.dominant_regime(14.0) == "sea"
    assert_guarantees(tuned)


def test_smooth_peaks_do_not_move_by_default():
    """A Gaussian's mean is where its regime is, not a corner: nothing may move, and
    the report says tuning cannot help instead of raising."""
    model = SurgeModel(
        mass=1000.0, curve=PowerLaw(50.0, 2.0), speed_range=(0.0, 10.0), tolerance=0.3,
        regimes=[Regime("slow", Membership("gaussmf", (0.0, 3.0))),
                 Regime("fast", Membership("gaussmf", (10.0, 3.0)))])
    assert default_free(model) == []
    tuned, report = tune(model, "resistance")
    assert tuned is model and not report.helpful and report.evaluations == 0
    assert "no membership corner lies in an overlap" in report.verdict
    assert "tuning cannot help" in report.summary()


def test_report_says_when_tuning_cannot_help():
    """Issue 12, item 3: a gain below ``min_gain`` is reported as no help. (With the
    node-exact nominal the container ship gains about 8 %; below 50 % counts as none.)"""
    model = load_model(CONFIGS / "container_ship.yaml")
    _, report = tune(model, "resistance", min_gain=0.5)
    assert report.improvement < 0.5 and not report.helpful
    assert "below the 50 % that counts as a gain" in report.verdict
    assert "the worst error" in report.verdict and "m/s" in report.verdict
    assert "verdict: tuning cannot help:" in report.summary()
    _, helpful = tune(model, "resistance")
    assert helpful.improvement > MIN_GAIN and helpful.helpful
    with pytest.raises(ParameterError, match="min_gain must be a fraction in"):
        tune(model, min_gain=1.5)


def _significant_digits(x: float) -> int:
    text = f"{x:.17g}"
    shortest = repr(float(x))
    digits = shortest.replace("-", "").replace(".", "").split("e")[0].lstrip("0")
    assert float(shortest) == float(text)
    return len(digits.rstrip("0")) or 1


def test_tuned_numbers_are_rounded_to_the_digits_that_matter():
    """Issue 12, item 3: 4.291418578958147 was written for a 0.1 % gain."""
    model = small_model()
    tuned, report = tune(model, "resistance", free=SMALL_FREE, maxiter=3)
    assert report.digits is not None and report.digits < 8
    f = objective_function(model, "resistance")
    # the rounded model is the one checked and reported, within the stated tolerance
    assert report.after == f(tuned)
    assert report.optimum <= report.after <= report.optimum * (1 + ROUND_RTOL)
    for name in ("slow", "fast"):
        for before, after in zip(params(model, name), params(tuned, name), strict=True):
            if after != before:
                assert _significant_digits(after) <= report.digits
    # one digit fewer breaks the tolerance (or the model's checks): the fewest digits
    if report.digits > 1:
        fewer = tune_module._round_significant
        x = [fewer(p, report.digits - 1) if p != q else p
             for name in ("slow", "fast")
             for p, q in zip(params(tuned, name), params(model, name), strict=True)]
        regimes = [Regime("slow", Membership("trapmf", tuple(x[:4]))),
                   Regime("fast", Membership("trapmf", tuple(x[4:])))]
        try:
            value = f(SurgeModel(mass=1000.0, added_mass=100.0, curve=PowerLaw(50.0, 2.0),
                                 speed_range=(0.0, 10.0), tolerance=0.2, regimes=regimes))
        except Exception:  # noqa: BLE001 - infeasible counts as breaking it
            value = np.inf
        assert value > report.optimum * (1 + ROUND_RTOL) or value > report.before
    assert "significant digit" in report.summary()
    # rounding off: every digit of the optimum
    _, exact = tune(model, "resistance", free=SMALL_FREE, maxiter=3, round_rtol=None)
    assert exact.digits is None and exact.after == exact.optimum


def test_rounding_happens_in_the_files_speed_unit():
    model = small_model()
    tuned, report = tune(model, "resistance", free=SMALL_FREE, maxiter=3,
                         round_speed_unit=KNOT)
    for name in ("slow", "fast"):
        for before, after in zip(params(model, name), params(tuned, name), strict=True):
            if after != before:
                assert _significant_digits(after / KNOT) <= report.digits
    with pytest.raises(ParameterError, match="round_speed_unit must be a speed > 0"):
        tune(model, round_speed_unit=0.0)


def test_nothing_to_gain_returns_the_model_itself():
    model = load_model(CONFIGS / "paper_example.yaml")  # one rule: nothing to move
    tuned, report = tune(model, "resistance", maxiter=2, max_evaluations=30)
    assert tuned is model
    assert report.after == report.before
    assert "unchanged" in report.summary()


def test_yaml_tune_specs_are_used(tmp_path):
    loaded = load(CONFIGS / "container_ship.yaml")
    tuned, report = tune(loaded.model, "speed", free=loaded.tune,
                         manoeuvres=loaded.manoeuvres, **FAST)
    assert report.after <= report.before
    man_b, man_a = params(loaded.model, "manoeuvring"), params(tuned, "manoeuvring")
    sea_b, sea_a = params(loaded.model, "sea"), params(tuned, "sea")
    assert man_a[:2] == man_b[:2] and sea_a[2:] == sea_b[2:]
    assert 3.0 <= man_a[2] <= 6.5 and 6.5 <= man_a[3] <= 10.0
    assert 3.0 <= sea_a[0] <= 6.5 and 6.5 <= sea_a[1] <= 10.0
    assert_guarantees(tuned)


def test_tune_nodes_moves_interior_nodes_only():
    nodes = (0.0, 1.5, 3.0, 4.5, 6.0)  # slack: the tolerance allows other nodes
    model = small_model(nodes=nodes, tolerance=1.0)
    tuned, report = tune(model, "speed", free=[], tune_nodes=True, **FAST)
    assert report.after < report.before
    new = next(r for r in tuned.regimes if r.name == "slow").nodes
    assert new[0] == 0.0 and new[-1] == 6.0 and len(new) == len(nodes)
    assert np.all(np.diff(new) > 0)
    for k in range(1, len(nodes) - 1):
        assert nodes[k - 1] <= new[k] <= nodes[k + 1]
    assert new != nodes
    # a regime whose nodes did not change keeps letting the model choose them
    assert next(r for r in tuned.regimes if r.name == "fast").nodes is None
    assert params(tuned, "slow") == params(model, "slow")
    assert report.nodes_after["slow"] == list(new)
    assert_guarantees(tuned)


def test_tune_nodes_with_membership_parameters():
    model = small_model(tolerance=0.2)
    tuned, report = tune(model, "resistance", free=SMALL_FREE[1:], tune_nodes=True, **FAST)
    assert report.after <= report.before
    assert_guarantees(tuned)


def test_tune_nodes_reports_the_first_stages_rounding_when_the_nodes_do_not_move():
    # a last review: when the second stage moved nothing, the report lost the first
    # stage's digits and gave its rounded objective as the unrounded optimum
    model = small_model(tolerance=0.5)
    _, alone = tune(model, "resistance", free=SMALL_FREE, **FAST)
    _, both = tune(model, "resistance", free=SMALL_FREE, tune_nodes=True, **FAST)
    assert alone.digits is not None
    assert (both.digits, both.optimum, both.after) == (alone.digits, alone.optimum,
                                                       alone.after)


def test_tune_nodes_is_never_worse_than_the_memberships_alone():
    # a hostile review: on the container ship, nodes and memberships together ended
    # where they began (0 %, 317 of 495 candidates infeasible: the model's own nodes
    # pack every cell to the tolerance) while the memberships alone gained 7.5 %
    loaded = load(CONFIGS / "container_ship.yaml")
    free = list(loaded.tune)
    _, alone = tune(loaded.model, "resistance", free=free)
    tuned, both = tune(loaded.model, "resistance", free=free, tune_nodes=True)
    assert alone.helpful and alone.after < 0.95 * alone.before
    assert both.helpful and both.after <= alone.after * (1.0 + ROUND_RTOL)
    assert both.evaluations > alone.evaluations  # both stages are counted
    assert_guarantees(tuned)


def test_explicit_nodes_are_kept_without_tune_nodes():
    nodes = (0.0, 1.5, 3.0, 4.5, 6.0)
    model = small_model(nodes=nodes, tolerance=1.0)
    tuned, _ = tune(model, "resistance", free=SMALL_FREE, **FAST)
    assert next(r for r in tuned.regimes if r.name == "slow").nodes == nodes
    assert params(tuned, "slow")[3] == 6.0  # moving the support end would break the nodes
    assert_guarantees(tuned)


def test_report_summary_and_callback():
    calls = []
    model = small_model()
    _, report = tune(model, "resistance", free=SMALL_FREE, steps=41, maxiter=3,
                     max_evaluations=80, callback=lambda i, f: calls.append((i, f)))
    assert [i for i, _ in calls] == list(range(1, len(calls) + 1))
    assert all(f >= report.after for _, f in calls)
    assert [f for _, f in calls] == sorted((f for _, f in calls), reverse=True)
    text = report.summary()
    assert "objective: resistance [N]" in text and "% lower" in text
    assert "slow: [0, 0, 4, 6] -> [" in text and "(speeds in m/s, sigmoid slopes in s/m)" in text
    assert "np.float64" not in text
    assert 0.0 < report.improvement < 1.0
    assert report.iterations >= 1 and report.message


def test_default_bounds():
    rng = (0.0, 10.0)
    assert default_bounds(Membership("trapmf", (0, 0, 4, 6)), 2, rng) == (0.0, 10.0)
    assert default_bounds(Membership("gaussmf", (5.0, 2.0)), 1, rng) == (0.01, 10.0)
    assert default_bounds(Membership("sigmf", (5.0, 2.0)), 1, rng) == (0.2, 20.0)
    assert default_bounds(Membership("sigmf", (5.0, -2.0)), 1, rng) == (-20.0, -0.2)
    assert default_bounds(Membership("gbellmf", (2.0, 3.0, 5.0)), 1, rng) == (0.3, 30.0)
    assert default_bounds(Membership("gaussmf", (12.0, 2.0)), 0, rng) == (0.0, 12.0)


def test_tuning_sigmoid_and_gaussian_shapes():
    model = SurgeModel(
        mass=1000.0, curve=PowerLaw(50.0, 2.0), speed_range=(0.0, 10.0), tolerance=0.3,
        regimes=[Regime("slow", Membership("zmf", (3.0, 7.0))),
                 Regime("fast", Membership("sigmf", (5.0, 1.5)))],
    )
    tuned, report = tune(model, "resistance", **FAST)
    assert report.after <= report.before
    assert params(tuned, "fast")[1] > 0  # the slope kept its sign
    assert_guarantees(tuned)


# --- bad arguments ----------------------------------------------------------------------------


@pytest.mark.parametrize("kwargs, match", [
    ({"objective": "power"}, "objective must be one of \\('resistance', 'speed'\\)"),
    ({"maxiter": 0}, "maxiter must be an integer >= 1, got 0"),
    ({"maxiter": 2.5}, "maxiter must be an integer"),
    ({"max_evaluations": 0}, "max_evaluations must be an integer >= 1"),
    ({"objective": "speed", "steps": 1}, "steps must be an integer >= 2, got 1"),
    ({"free": [FreeParameters("medium", (0,))]}, "regime 'medium'; the model has"),
    ({"free": [FreeParameters("slow", (4,))]}, "free index 4 is outside 0..3"),
    ({"free": [FreeParameters("slow", (2,), ((5.0, 6.0),))]},
     r"bounds \(5.0, 6.0\) of params\[2\] \(c\) must contain its value 4.0"),
    ({"free": [FreeParameters("slow", (2,), ((5.0, 5.0),))]}, "low < high"),
    ({"free": [FreeParameters("slow", (2, 3), ((3.0, 5.0),))]}, "2 free indices but 1 bounds"),
    ({"free": [FreeParameters("slow", (2,)), FreeParameters("slow", (3,))]}, "twice"),
    ({"free": []}, "nothing to tune"),
    ({"objective": "speed", "manoeuvres": []}, "at least one manoeuvre"),
])
def test_bad_arguments(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        tune(small_model(), **kwargs)


# --- files ------------------------------------------------------------------------------------


def test_tune_command_on_the_container_ship_is_fast_and_keeps_the_text(tmp_path, capsys):
    source = CONFIGS / "container_ship.yaml"
    start = time.perf_counter()
    # the YAML's tune specs; --force: below --min-gain 0.5 it would write nothing
    assert main(["tune", str(source), "-o", str(tmp_path / "tuned.yaml"), "--force",
                 "--min-gain", "0.5"]) == 0
    assert time.perf_counter() - start < 30.0  # about 1 s
    assert "verdict: tuning cannot help" in capsys.readouterr().out
    text = (tmp_path / "tuned.yaml").read_text()
    assert text.splitlines()[0] == source.read_text().splitlines()[0]
    assert "# [kg] rigid-body mass" in text and "tune: {free: [2, 3]" in text
    assert_guarantees(load_model(tmp_path / "tuned.yaml"))


def test_tune_command_speed_objective_knots_file_stays_in_knots(tmp_path, capsys):
    text = """\
# a ship in knots
units: {speed: knots, force: kN}
mass: 1000.0
resistance: {law: power, coefficient: 0.0134, exponent: 2.0}   # kN/kn^2
speed_range: [0.0, 20.0]   # knots
tolerance: 0.4             # knots
regimes:
  - name: slow   # manoeuvring
    membership: {shape: trapmf, params: [0.0, 0.0, 8.0, 12.0]}
    tune: {free: [2, 3], bounds: [[6.0, 10.0], [10.0, 14.0]]}
  - name: fast
    membership: {shape: trapmf, params: [8.0, 12.0, 20.0, 20.0]}
manoeuvres:
  - {name: push, thrust: [2.0], times: [0.0], u0: 1.0, duration: 60.0}
"""
    source = tmp_path / "knots.yaml"
    source.write_text(text)
    loaded = load(source)
    _, report = tune(loaded.model, "speed", free=loaded.tune, manoeuvres=loaded.manoeuvres,
                     steps=41, maxiter=2, max_evaluations=60, round_speed_unit=KNOT)
    assert report.after < report.before
    code = main(["tune", str(source), "-o", str(tmp_path / "tuned.yaml"), "--objective",
                 "speed", "--steps", "41", "--maxiter", "2", "--max-evaluations", "60",
                 "--force"])
    assert code == 0, capsys.readouterr().err
    # all of it in the file's units (a new user's review: SI, with knots only at the end)
    shown = capsys.readouterr().out
    assert "objective: speed [knots]" in shown and " knots; rules " in shown
    assert "membership params (speeds in knots, sigmoid slopes in 1/knots):" in shown
    assert "slow: [0, 0, 8, 12] -> [" in shown and "m/s" not in shown.split("verdict")[0]
    out = (tmp_path / "tuned.yaml").read_text()
    assert "# a ship in knots" in out and "# manoeuvring" in out and "# kN/kn^2" in out
    assert "units: {speed: knots, force: kN}" in out
    assert "speed_range: [0.0, 20.0]   # knots" in out
    tuned = load_model(tmp_path / "tuned.yaml")
    c, d = params(tuned, "slow")[2:]
    assert 6.0 * KNOT <= c <= 10.0 * KNOT and 10.0 * KNOT <= d <= 14.0 * KNOT
    assert_allclose([c, d], report.parameters_after["slow"][2:], rtol=1e-14)
    # the file holds knots: values between the knots bounds, not m/s
    import yaml

    written = yaml.safe_load(out)["regimes"][0]["membership"]["params"]
    assert 6.0 <= written[2] <= 10.0 and 10.0 <= written[3] <= 14.0
    assert_allclose(written[2:], np.array([c, d]) / KNOT, rtol=1e-14)
    # rounded in knots, as the file holds them: short numbers
    assert all(_significant_digits(w) <= report.digits for w in written[2:])
    assert_guarantees(tuned)


# --- manoeuvres and failure modes of the speed objective --------------------------------------


@pytest.mark.parametrize("args, match", [
    (("", "thrust", (0.0,), (1.0,), 0.0, 1.0), "name must be a non-empty string"),
    (("m", "torque", (0.0,), (1.0,), 0.0, 1.0), "kind must be 'thrust' or 'shaft_speed'"),
    (("m", "thrust", (0.0, 1.0), (1.0,), 0.0, 1.0), "equal, non-zero lengths, got 2 and 1"),
    (("m", "thrust", (2.0, 1.0), (1.0, 2.0), 0.0, 1.0), "never decrease"),
    (("m", "thrust", (0.0,), (float("nan"),), 0.0, 1.0), "must be finite"),
    (("m", "thrust", (0.0,), (1.0,), 0.0, 0.0), "duration must be finite and > 0"),
])
def test_manoeuvre_validation(args, match):
    with pytest.raises(ParameterError, match=match):
        Manoeuvre(*args)


def test_manoeuvre_grid_holds_the_corners():
    m = Manoeuvre("ramp", "shaft_speed", (0.0, 3.3, 7.1), (0.2, 0.8, 0.8), 0.0, 10.0)
    t, inputs = m.inputs(11)
    assert {3.3, 7.1} <= set(t.tolist()) and t[0] == 0.0 and t[-1] == 10.0
    assert_allclose(inputs["shaft_speed"](t), np.interp(t, m.times, m.values))
    with pytest.raises(ParameterError, match="steps must be an integer >= 2, got 1"):
        m.grid(1)


def test_speed_objective_needs_a_propeller_for_a_shaft_speed():
    spin = Manoeuvre("spin", "shaft_speed", (0.0,), (1.5,), 0.0, 10.0)
    with pytest.raises(ParameterError,
                       match="gives a shaft speed but model 'small' has no propeller"):
        objective_function(small_model(), "speed", manoeuvres=[spin])


def test_speed_objective_reports_a_table_left_behind():
    from fuzzyship import DomainError
    from fuzzyship.curves import TabulatedResistance

    model = SurgeModel(mass=100.0, curve=TabulatedResistance([0, 2, 4], [0, 40, 160]),
                       speed_range=(0.0, 4.0), tolerance=0.5,
                       regimes=[Regime("all", Membership("trapmf", (0, 0, 4, 4)))])
    flat_out = Manoeuvre("flat out", "thrust", (0.0,), (500.0,), 1.0, 30.0)
    with pytest.raises(DomainError, match="manoeuvre 'flat out': the exact speed leaves"):
        objective_function(model, "speed", manoeuvres=[flat_out])
    with pytest.raises(ParameterError, match="objective must be one of"):
        objective_function(model, "fuel")


def test_tune_module_does_no_file_io_or_printing():
    """Issue 12, item 7: ``tune_file`` read, wrote and printed inside the computation
    module; the CLI now loads, tunes with the pure :func:`tune` and writes."""
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(tune_module))
    calls = {node.func.id for node in ast.walk(tree)
             if isinstance(node, ast.Call) and isinstance(node.func, ast.Name)}
    attrs = {node.attr for node in ast.walk(tree) if isinstance(node, ast.Attribute)}
    assert not {"print", "open"} & calls
    assert not {"write_tuned", "load", "write_text", "read_text"} & attrs
    assert not hasattr(tune_module, "tune_file")


def test_tuning_never_closes_a_ramp_into_a_jump():
    # a hostile review: tune(ship, "speed") pushed the manoeuvring regime to
    # trapmf(0, 0, 8, 8) and the sea regime to (5.482, 5.482, 17, 17); the blended lines
    # then jumped, and constant thrusts between the two sides of a jump stopped the
    # engine ("thrust chatters ... bang-bang law") in simulate, step and the env
    ship = load_model(CONFIGS / "container_ship.yaml")
    tuned, report = tune(ship, "speed")
    lo, hi = ship.speed_range
    for r in tuned.regimes:
        a, b, c, d = r.membership.params
        for left, right in ((a, b), (c, d)):
            if right > lo and left < hi:  # a ramp inside the range
                assert right - left >= tune_module.MIN_RAMP * (hi - lo) * (1 - 1e-9)
    assert report.after < report.before  # it still helps
    t = np.linspace(0.0, 3000.0, 601)
    for thrust, u0 in ((428e3, 7.0), (198.7e3, 5.0)):  # between the sides of the old jumps
        assert tuned.simulate(thrust, t, u0).ok
    assert_guarantees(tuned)


def test_a_crisp_model_stays_tunable():
    # a partition the user made crisp keeps its jumps: the limit is the narrower one
    crisp = SurgeModel(
        mass=1000.0, added_mass=100.0, curve=PowerLaw(50.0, 2.0), speed_range=(0.0, 10.0),
        tolerance=0.2, name="crisp",
        regimes=[Regime("slow", Membership("trapmf", (0.0, 0.0, 5.0, 5.0))),
                 Regime("fast", Membership("trapmf", (5.0, 5.0, 10.0, 10.0)))])
    free = [FreeParameters("slow", (2, 3), ((4.0, 6.0), (4.0, 6.0)))]
    tuned, report = tune(crisp, "resistance", free=free, **FAST)
    # candidates are tried, not all refused for their zero-width ramp
    assert report.infeasible < report.evaluations and np.isfinite(report.after)


def test_smooth_ramps_keep_their_width_too():
    # a maintainer's review: zmf(3, 3 + 1e-12) is the same jump as a vertical trapmf
    # edge; on the container ship the speed objective took zmf(5, 8) to (7.9996, 8) and
    # smf(5, 8) to (5.4817, 5.4818)
    import dataclasses

    ship = load_model(CONFIGS / "container_ship.yaml")
    model = dataclasses.replace(ship, regimes=[
        Regime("manoeuvring", Membership("zmf", (5.0, 8.0))),
        Regime("sea", Membership("smf", (5.0, 8.0)))])
    tuned, report = tune(model, "speed")
    assert report.improvement > MIN_GAIN
    for r in tuned.regimes:
        a, b = r.membership.params
        assert b - a >= tune_module.MIN_RAMP * 17.0 * (1 - 1e-9)


def test_a_move_the_objective_does_not_feel_goes_back():
    # a new user's review: with the worst error set elsewhere, a sigmoid's centre went
    # from 4 to 5.0 for a gain of 0 %, and --force wrote 5.0 where the file said 4
    model = SurgeModel(
        mass=1.5e5, curve=PowerLaw(1.2e3, 2.0), speed_range=(0.0, 8.0), tolerance=0.1,
        regimes=[Regime("slow", Membership("zmf", (3.0, 5.0))),
                 Regime("fast", Membership("sigmf", (4.0, 3.0)))])
    tuned, report = tune(model, "resistance")
    assert report.improvement < MIN_GAIN
    assert params(tuned, "fast") == params(model, "fast")


def test_a_reference_that_cannot_finish_names_the_manoeuvre(monkeypatch):
    # a maintainer's review: the speed objective's reference failure told a tune user to
    # "simulate without reference=True" and named no manoeuvre
    import fuzzyship.simulate as sim
    from fuzzyship.errors import ReferenceFailure

    monkeypatch.setattr(sim, "REFERENCE_CALLS", 20)
    monkeypatch.setattr(sim, "REFERENCE_CALLS_PER_OUTPUT", 0)
    push = Manoeuvre("push", "thrust", (0.0,), (2000.0,), 1.0, 30.0)
    with pytest.raises(ReferenceFailure, match=r"manoeuvre 'push': the speed objective needs "
                       r"its exact speed, and the exact reference .* did not finish") as info:
        tune(small_model(), "speed", free=SMALL_FREE, manoeuvres=[push], **FAST)
    assert "reference=True" not in str(info.value)


def test_tuning_keeps_the_models_interval_parameters():
    # a hostile review: candidates were built without the model's uncertainty, so the
    # tuned model's bounds missed members of the family by 1.4 m/s, and the speed
    # objective compared the family's nominal before with the bare model's after (a
    # "97 %" gain that was 0.14 %)
    loaded = load(CONFIGS / "container_ship_uncertain.yaml")
    model = loaded.model
    tuned, report = tune(model, "speed", free=loaded.tune, manoeuvres=loaded.manoeuvres,
                         maxiter=2, max_evaluations=40)
    assert tuned.uncertainty == model.uncertainty
    assert report.model_after.uncertainty == model.uncertainty
    # the gain is the tuned model's own, scored again from scratch
    rescored = objective_function(tuned, "speed", manoeuvres=loaded.manoeuvres)
    assert report.after == pytest.approx(rescored(tuned), rel=1e-9)


def test_nothing_to_tune_says_why():
    # a hostile review: with tune_nodes=True it said "tune_nodes is False"
    one = SurgeModel(mass=1000.0, curve=PowerLaw(50.0, 2.0), speed_range=(0.0, 1.0),
                     tolerance=5.0, regimes=[Regime("all", Membership("trapmf", (0, 0, 1, 1)))])
    with pytest.raises(ParameterError, match="no regime has an interior rule node to move"):
        tune(one, free=[], tune_nodes=True)


def test_progress_shows_a_bar_and_still_calls_the_callback(capsys):
    # a new user's review: fs.tune(ship, "speed", tune_nodes=True) ran 19 s silently
    import fuzzyship as fs

    ship = fs.load_model(Path(__file__).parents[1] / "configs" / "container_ship.yaml")
    calls = []
    plain = fs.tune(ship, maxiter=3)
    tuned, report = fs.tune(ship, maxiter=3, progress=True,
                            callback=lambda i, best: calls.append((i, best)))
    assert calls and len(calls) == report.iterations
    assert report.after == plain[1].after  # the same search
    err = capsys.readouterr().err
    assert "tune (resistance), Powell iterations:" in err
    # it closes at the real count, full, not stalled at 2/3
    assert err.rstrip().split("\r")[-1].split("|")[2].startswith(
        f" {report.iterations}/{report.iterations} ")
    # a bad argument is refused before any bar is drawn
    with pytest.raises(ParameterError, match="objective must be one of"):
        fs.tune(ship, "sped", progress=True)
    assert capsys.readouterr().err == ""


def test_progress_passes_every_argument_on():
    # a maintainer's review: the first progress path passed its arguments by hand, and
    # one added later would have been dropped; tune_nodes must reach the search
    import fuzzyship as fs

    ship = fs.load_model(Path(__file__).parents[1] / "configs" / "container_ship.yaml")
    plain = fs.tune(ship, maxiter=2, tune_nodes=True, min_gain=0.5)[1]
    shown = fs.tune(ship, maxiter=2, tune_nodes=True, min_gain=0.5, progress=True)[1]
    assert shown.after == plain.after and shown.evaluations == plain.evaluations
    assert shown.nodes_after == plain.nodes_after and shown.helpful == plain.helpful
