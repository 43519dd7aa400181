"""Tests of the one compiled engine (fuzzyship.engine) through its public entries.

Every input path the engine knows is checked against an independent reference:
``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-12) on the exact curve, restarted at every
corner and jump of the programme. The enclosure ``lower <= exact <= upper`` is asserted
with a slack of ``SLACK * max(1, |u|)`` for the reference's own error, and nothing wider.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numba
import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from fuzzyship import blend, engine
from fuzzyship.controllers import SpeedFeedback
from fuzzyship.curves import PowerLaw
from fuzzyship.errors import ParameterError, PerformanceWarning
from fuzzyship.membership import Membership
from fuzzyship.model import Regime, SurgeModel
from fuzzyship.programme import Programme
from fuzzyship.propulsion import rpm_to_rev_per_s
from helpers import restarted_solution, stress_module

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
SLACK = 1e-10


@pytest.fixture(scope="module")
def small():
    """Two overlapping trapezoids on [0, 10] m/s, R = 20 u^2 N, 1100 kg."""
    return SurgeModel(
        mass=1000.0, added_mass=100.0, curve=PowerLaw(20.0, 2.0), speed_range=(0.0, 10.0),
        tolerance=0.2,
        regimes=[Regime("slow", Membership("trapmf", (0, 0, 3, 5))),
                 Regime("fast", Membership("trapmf", (3, 5, 10, 10)))])


def exact(model, force, edges, t, u0):
    """Exact speed at ``t`` for scalar ``u0``: ``force(t, u)`` of floats, restarted at
    every time in ``edges`` (the programme's corners and jumps), each piece evaluating
    the force one-sided (``force(t, u, piece_mid)``)."""
    m, curve = model.total_mass, model.curve
    return restarted_solution(lambda tt, u, mid: (force(tt, u, mid) - float(curve(u))) / m,
                              t, u0, edges)


def assert_encloses(res, ref, row=None):
    lower = res.lower if row is None else res.lower[row]
    upper = res.upper if row is None else res.upper[row]
    slack = SLACK * np.maximum(1.0, np.abs(ref))
    assert np.all(lower <= ref + slack), float(np.max(lower - ref))
    assert np.all(ref <= upper + slack), float(np.max(ref - upper))


# -- outputs you don't pay for ------------------------------------------------------------


def test_final_and_summary_agree_with_all(ship):
    rng = np.random.default_rng(1)
    u0 = rng.uniform(0.0, 14.0, 50)
    thrust = rng.uniform(0.0, 1.3e6, 50)
    t = np.linspace(0.0, 800.0, 401)
    full = ship.simulate(thrust, t, u0)
    final = ship.simulate(thrust, t, u0, outputs="final")
    summary = ship.simulate(thrust, t, u0, outputs="summary")
    assert not final.has_trajectories and final.minimum is None
    # a new user's review: the trajectories were None, and res.nominal[:, -1] a TypeError
    for name in ("nominal", "lower", "upper"):
        with pytest.raises(ParameterError, match=f"{name} needs the trajectories: run "
                           "simulate\\(..., outputs='all'\\), not outputs='summary' "
                           "\\(which keeps .final, .minimum and .maximum\\)"):
            getattr(summary, name)
    assert "outputs='final', scenarios=50, times=401 over [0, 800] s" in repr(final)
    # a maintainer's review: hasattr and getattr with a default must answer, not raise
    assert not hasattr(summary, "nominal") and getattr(final, "lower", None) is None
    # and a result built by hand, with no final, still has a repr
    from fuzzyship.simulate import SimulationResult

    one = SimulationResult(t, full.nominal[0], full.lower[0], full.upper[0], full.band, None,
                           (), full.numerical_margin[0], ship)
    assert "outputs='all', scenarios=1, times=401" in repr(one)
    # the same clocks: identical unwidened speeds, and a margin at least as wide
    assert_array_equal(final.final.nominal, full.nominal[:, -1])
    assert_array_equal(summary.final.nominal, full.nominal[:, -1])
    assert np.all(final.final.lower <= full.lower[:, -1])
    assert np.all(final.final.upper >= full.upper[:, -1])
    assert np.all(final.numerical_margin >= full.numerical_margin[:, -1])
    # summary: the extremes over the run, widened outward by the largest margin
    assert np.all(summary.minimum.lower <= full.lower.min(axis=1))
    assert np.all(summary.maximum.upper >= full.upper.max(axis=1))
    assert_array_equal(summary.minimum.nominal, np.minimum(full.nominal.min(axis=1),
                                                           summary.minimum.nominal))
    assert np.all(summary.minimum.nominal <= full.nominal.min(axis=1))
    assert np.all(summary.maximum.nominal >= full.nominal.max(axis=1))
    # conservative by at most the largest margin of the run, and no more
    assert np.all(full.lower.min(axis=1) - summary.minimum.lower
                  <= summary.numerical_margin + 1e-12)
    assert np.all(summary.maximum.upper - full.upper.max(axis=1)
                  <= summary.numerical_margin + 1e-12)
    with pytest.raises(ParameterError, match="outputs='all'"):
        final.valid  # noqa: B018
    with pytest.raises(ParameterError, match="outputs must be one of"):
        ship.simulate(thrust, t, u0, outputs="everything")


def test_summary_bounds_enclose_the_exact_extremes(small):
    t = np.linspace(0.0, 60.0, 3)  # few outputs: the extremes come from step ends
    res = small.simulate(Programme([0, 20, 20, 60], [1500, 1500, 200, 200]), t, 1.0,
                         outputs="summary")

    def force(tt, u, mid):
        return 1500.0 if mid < 20 else 200.0

    fine = np.linspace(0.0, 60.0, 6001)
    ref = exact(small, force, [20.0], fine, 1.0)
    assert res.minimum.lower <= ref.min() + SLACK
    assert res.maximum.upper >= ref.max() - SLACK
    assert res.final.lower <= ref[-1] <= res.final.upper


# -- one clock per trajectory --------------------------------------------------------------


def test_a_batch_is_exactly_its_scenarios_run_one_by_one(ship):
    rng = np.random.default_rng(2)
    u0 = rng.uniform(0.0, 14.0, 7)
    t = np.linspace(0.0, 600.0, 121)
    thrust = np.where(t < 300, 1e6, 3e5)[None, :] * rng.uniform(0.5, 1.0, (7, 1))
    batch = ship.simulate(thrust, t, u0)
    for i in range(7):
        one = ship.simulate(thrust[i], t, u0[i])
        assert_array_equal(batch.nominal[i], one.nominal)
        assert_array_equal(batch.lower[i], one.lower)
        assert_array_equal(batch.upper[i], one.upper)


# -- step sizes at kinks ---------------------------------------------------------------


@pytest.mark.parametrize("rate0, slope, d", [(0.5, -0.2, 1.0), (-0.5, -0.2, -1.5),
                                             (0.5, 0.3, 2.0), (0.5, -1e-12, 1.0)])
def test_the_time_to_a_kink_is_exact_for_a_rate_linear_in_speed(rate0, slope, d):
    # du/dt = rate0 + slope (u - u0): u - u0 = rate0/slope (exp(slope t) - 1), so the
    # speed has moved by d at t = log(1 + slope d / rate0) / slope, aimed 0.1 % past
    exact_time = (np.log1p(slope * d / rate0) / slope if abs(slope) > 1e-9
                  else d / rate0)
    assert engine._reach_time(d, rate0, slope) == pytest.approx(1.001 * exact_time,
                                                                rel=1e-9)


def test_a_kink_behind_an_equilibrium_is_never_reached():
    # du/dt = 0.5 - 0.2 (u - u0) settles 2.5 m/s on: a kink 3 m/s on is not ahead in time
    assert engine._reach_time(3.0, 0.5, -0.2) == np.inf
    assert engine._reach_end(0.0, 10.0, 5.0, 0.5, -0.2) == np.inf
    assert engine._reach_end(0.0, 10.0, 5.0, 0.5, 0.0) == pytest.approx(1.001 * 10.0)
    assert engine._reach_end(0.0, 10.0, 5.0, -0.5, 0.0) == pytest.approx(1.001 * 10.0)
    assert engine._reach_end(0.0, 10.0, 10.0, 0.5, 0.0) == np.inf  # at the end already


def test_a_step_cut_short_resumes_the_size_the_error_control_wanted():
    assert engine._resumed_step(1e-3, 5e-3, 10.0) == 10.0  # cut short: back to h_free
    assert engine._resumed_step(1e-3, 20.0, 10.0) == 20.0  # its own error asks for more
    assert engine._resumed_step(10.0, 50.0, 10.0) == 50.0  # not cut: the usual growth


def test_a_kink_near_a_steps_start_cuts_it_and_one_near_its_end_does_not():
    kinks = np.array([1.0, 2.0])
    # the estimate would not see a kink just after the start: cut there
    assert engine._kink_fraction(kinks, 0.995, 1.995) == pytest.approx(0.005)
    assert engine._kink_fraction(kinks, 2.005, 1.005) == pytest.approx(0.005)  # slowing
    # just before the end it is let through, as at the start within rounding of it
    assert engine._kink_fraction(kinks, 0.005, 1.005) == 1.0
    assert engine._kink_fraction(kinks, 1.0 - 1e-14, 1.5) == 1.0
    assert engine._kink_fraction(kinks, 0.2, 1.3) == pytest.approx(8.0 / 11.0)
    assert engine._kink_fraction(kinks, 1.2, 1.8) == 1.0  # none crossed


def test_kinks_cost_few_steps(ship):
    """From 1 to 13 m/s the container ship crosses 21 kinks of its blend. Each costs about
    two steps: one aimed just past it, and at times a short one where the aim fell short
    of it. Growing back by fivefold from that short step cost about six a kink (123-135
    steps at rtol 1e-6, 177-182 at the default)."""
    kinks = ship.table.kinks
    crossed = int(np.sum((kinks > 1.0) & (kinks < 13.0)))
    assert crossed == 21
    thrust = float(ship.resistance(13.0))
    res = ship.simulate(thrust, [0.0, 3000.0], 1.0, outputs="final", rtol=1e-6)
    assert np.all(res.steps <= 3 * crossed + 10), res.steps  # 52 each
    assert res.final.nominal == pytest.approx(13.0, abs=1e-5)
    assert res.final.lower <= 13.0 <= res.final.upper
    assert res.rigorous


def engine_runs(monkeypatch):
    """Every ``run_lines`` result array ``(lines, n, RESULT_FIELDS)`` of the calls to come,
    appended to the list returned."""
    import fuzzyship.simulate as simulate_module

    runs = []
    run_lines = simulate_module.run_lines

    def recorded(*args, **kwargs):
        out = run_lines(*args, **kwargs)
        runs.append(out[2])
        return out

    monkeypatch.setattr(simulate_module, "run_lines", recorded)
    return runs


RETRIES = engine.RESULT_FIELDS.index("retries")
PROVED = engine.RESULT_FIELDS.index("proved")


def test_a_step_the_proof_does_not_cover_is_retried_shorter(monkeypatch):
    """Batch seed 2810729728 of ``benchmarks/stress.py`` (near-linear, 20 scenarios): some
    bounds' steps are not covered by the proof at the length the error control chose.
    Each is retried at half its length and then covered, and the result is rigorous.
    (The engine counts the retries: ``RESULT_FIELDS`` ``"retries"``.)"""
    runs = engine_runs(monkeypatch)
    r = stress_module().run_batch(2810729728, 20)
    assert r["kind"] == "near-linear"
    assert r["violations"] == 0
    assert r["rigorous"] == r["results"] == 1 and len(runs) == 1
    bounds = runs[0][1:]  # the lower and upper lines
    retried = bounds[..., RETRIES] > 0
    assert retried.sum() >= 2 and np.all(bounds[retried, PROVED] == 1)
    assert np.all(bounds[..., RETRIES] <= engine.PROOF_RETRIES)
    assert np.all(runs[0][0, :, RETRIES] == 0)  # the nominal proves nothing


def test_a_step_is_capped_where_the_proof_needs_it_short():
    """Batch seed 3061004373 of ``benchmarks/stress.py`` (touch, 20 scenarios): where the
    net force grows with speed, the error control's step had ``lip h > 0.69``, which the
    proof does not cover, and halving it did not last. The next step is now capped at
    0.6 / lip of the last proved step (engine._lip_cap), and the result is rigorous."""
    assert engine._lip_cap(0.0, 1e-3) == np.inf
    assert engine._lip_cap(2.0, 1e-3) == pytest.approx(0.3)
    assert engine._lip_cap(2.0, 1e-2) == np.inf  # 0.3 s steps would be over 1 % of the limit
    r = stress_module().run_batch(3061004373, 20)
    assert r["kind"] == "touch"
    assert r["violations"] == 0
    assert r["rigorous"] == r["results"] == 1


def test_when_the_retries_do_not_help_the_estimate_takes_over_and_says_so(monkeypatch):
    """Batch seed 1963803387 of ``benchmarks/stress.py`` (summary, 20 scenarios): a bound
    takes a step the proof does not cover, even retried at half length. Its margin then
    falls back to the estimate, the result says why, and the bounds still enclose the
    exact speed."""
    reasons = []
    simulate = SurgeModel.simulate

    def recorded(self, *args, **kwargs):
        res = simulate(self, *args, **kwargs)
        reasons.append(res.rigour)
        return res

    monkeypatch.setattr(SurgeModel, "simulate", recorded)
    runs = engine_runs(monkeypatch)
    r = stress_module().run_batch(1963803387, 20)
    assert r["kind"] == "summary" and r["violations"] == 0
    assert r["rigorous"] == 0 and len(reasons) == r["results"] == 2 == len(runs)
    for res in runs:
        # the lines that fell back used up their retries
        fell_back = res[1:, :, PROVED] == 0
        assert fell_back.any()
        assert np.all(res[1:, :, RETRIES][fell_back] == engine.PROOF_RETRIES)
    for reason in reasons:
        assert f"after up to {engine.PROOF_RETRIES} retries of such steps at half length" \
            in reason and "the margin is the estimate from there on" in reason


def test_the_parallel_lockstep_gives_the_serial_bits(ship, monkeypatch):
    """A Python law on enough trajectories runs the lockstep's parallel kernels; each
    scenario of it equals its own run, on the serial ones, bit for bit: held exits,
    outputs and summaries included."""
    calls = {"parallel": 0}
    for name in ("_lockstep_stage_parallel", "_lockstep_derivs_parallel",
                 "_lockstep_accept_parallel"):
        kernel = getattr(engine, name)

        def counted(*args, kernel=kernel):
            calls["parallel"] += 1
            return kernel(*args)

        monkeypatch.setattr(engine, name, counted)
    n = engine.PARALLEL_STEP_MIN // 3 + 20
    rng = np.random.default_rng(5)
    u0 = rng.uniform(0.0, 6.0, n)

    def law(tt, u):
        # astern thrust first: the slowest leave the range at 0, are held and released
        early = np.asarray(tt) < 100.0
        return np.clip(2e6 * (8.0 - u) + 3e5 * np.sin(tt / 40.0), np.where(early, -1e6, 0.0),
                       np.where(early, -5e5, 5e6))

    t = np.linspace(0.0, 300.0, 61)
    batch = {mode: ship.simulate(law, t, u0, on_exit="clip", outputs=mode)
             for mode in ("all", "summary", "final")}
    assert calls["parallel"] > 0  # the batch took the parallel kernels
    assert batch["all"].exits  # some were held
    before = calls["parallel"]
    for i in (*rng.choice(n, 4, replace=False), *(e.scenario for e in batch["all"].exits[:2])):
        one = ship.simulate(law, t, u0[i], on_exit="clip")
        for name in ("nominal", "lower", "upper"):
            assert_array_equal(getattr(batch["all"], name)[i], getattr(one, name), name)
        for mode, kept in (("summary", ("final", "minimum", "maximum")), ("final", ("final",))):
            alone = ship.simulate(law, t, u0[i], on_exit="clip", outputs=mode)
            for name in kept:
                for line in ("nominal", "lower", "upper"):
                    assert getattr(getattr(batch[mode], name), line)[i] == \
                        getattr(getattr(alone, name), line), (mode, name, line)
    assert calls["parallel"] == before  # three trajectories: the serial kernels


def test_the_parallel_kernels_on_two_threads():
    """The workers of pytest-xdist run numba on one thread (tests/conftest.py): the tests
    of the parallel kernels against the serial ones, bit for bit, run again here in a
    process of two threads, as a user's machine runs them."""
    import subprocess
    import sys

    if numba.config.NUMBA_NUM_THREADS >= 2:
        pytest.skip("this process runs numba on two threads or more: the tests ran here")
    root = Path(__file__).resolve().parents[1]
    tests = ["tests/test_engine.py::test_the_parallel_lockstep_gives_the_serial_bits",
             "tests/test_engine.py::"
             "test_the_serial_and_parallel_batch_kernels_give_the_same_bits",
             "tests/test_plant_interface.py::test_parallel_step_equals_the_serial_one"]
    env = {**os.environ, "NUMBA_NUM_THREADS": "2"}
    env.pop("PYTEST_XDIST_WORKER", None)
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:xdist", "-p",
                          "no:cacheprovider", "-o", "addopts=", *tests], cwd=root, env=env,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0 and "3 passed" in run.stdout, run.stdout[-2000:] + run.stderr


@pytest.mark.slow
@pytest.mark.parametrize("part", ["plain", "callable"])
def test_the_cache_warm_up_runs(part):
    """tests/conftest.py runs tests/warm_engine.py before the workers start and only
    reports a failure: this keeps the script in step with the API (2-3 s on a warm
    cache)."""
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[1]
    run = subprocess.run([sys.executable, str(root / "tests" / "warm_engine.py"), part],
                         cwd=root, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]


def test_no_recompilation_for_new_inputs(ship, small):
    """Read-only, integer and differently shaped inputs reuse one compiled kernel."""
    t = np.linspace(0.0, 100.0, 11)
    many = np.linspace(1.0, 8.0, engine.PARALLEL_BATCH_MIN)  # the parallel kernel
    ship.simulate(1e6, t, 5.0)
    ship.simulate(1e6, t, many)

    def signatures():
        return len(engine.integrate_batch.signatures) + len(engine.integrate_serial.signatures)

    before = signatures()
    frozen = np.linspace(0.0, 100.0, 11)
    frozen.flags.writeable = False
    for u0 in (5.0, many):
        ship.simulate(np.full(11, 1e6) if np.ndim(u0) == 0 else np.full((1, 11), 1e6),
                      frozen, u0)
        ship.simulate(Programme([0, 50, 50], [1e6, 1e6, 2e5]), t, np.round(u0))
        small.simulate(800, [0, 1, 2], np.round(u0))
        small.simulate(SpeedFeedback(small, 4.0, 500.0, thrust_limits=(0, 2000)), t, u0 / 8)
        n = np.linspace(1.0, 2.0, 11)
        ship.simulate(t=t, u0=u0, shaft_speed=n if np.ndim(u0) == 0 else n[None, :])
    assert signatures() == before


def test_the_serial_and_parallel_batch_kernels_give_the_same_bits(ship):
    """A run of PARALLEL_BATCH_MIN scenarios or more integrates them in parallel, fewer on
    one thread: each scenario's lines, margins and summaries are the same bits."""
    t = np.linspace(0.0, 400.0, 41)
    rng = np.random.default_rng(3)
    n = engine.PARALLEL_BATCH_MIN + 3
    u0 = rng.uniform(0.0, 12.0, n)
    thrust = Programme([0.0, 200.0, 200.0], np.column_stack(
        [rng.uniform(-2e5, 2e6, n), rng.uniform(-2e5, 2e6, n), rng.uniform(-2e5, 2e6, n)]))
    for mode in ("all", "summary"):
        batch = ship.simulate(thrust, t, u0, outputs=mode, on_exit="clip")
        for i in (0, 5, n - 1):
            alone = ship.simulate(Programme(thrust.times, thrust.values[i:i + 1]), t,
                                  u0[i:i + 1], outputs=mode, on_exit="clip")
            if mode == "all":
                for name in ("nominal", "lower", "upper", "numerical_margin"):
                    assert_array_equal(getattr(batch, name)[i], getattr(alone, name)[0], name)
            else:
                for field in ("final", "minimum", "maximum"):
                    for line in ("nominal", "lower", "upper"):
                        assert getattr(getattr(batch, field), line)[i] == \
                            getattr(getattr(alone, field), line)[0], (field, line)


# -- programmes: corners and true jumps ----------------------------------------------------


def test_programme_jumps_are_honoured_exactly(small):
    times = [0.0, 10.0, 10.0, 25.0, 40.0, 40.0]
    values = [400.0, 400.0, 1800.0, 900.0, 900.0, 0.0]
    prog = Programme(times, values)
    t = np.linspace(0.0, 60.0, 241)
    res = small.simulate(prog, t, 0.5, reference=True)

    def force(tt, u, mid):
        return float(np.interp(tt, [10, 25], [1800.0, 900.0])) if 10 < mid < 40 else \
            (400.0 if mid < 10 else 0.0)

    ref = exact(small, force, times, t, 0.5)
    assert_encloses(res, ref)
    assert_allclose(res.reference, ref, atol=1e-9)
    # the programme's own value: right-continuous at a jump
    assert prog(10.0) == 1800.0 and prog(9.999) == pytest.approx(400.0)
    assert prog(40.0) == 0.0


def test_a_short_pulse_between_outputs_is_seen(small):
    """Outputs only at 0 and 100 s; the pulse's corners still end steps."""
    prog = Programme([0, 50, 50, 52, 52], [300, 300, 1500, 1500, 300])
    res = small.simulate(prog, [0.0, 100.0], 3.87)

    def force(tt, u, mid):
        return 1500.0 if 50 < mid < 52 else 300.0

    ref = exact(small, force, [50.0, 52.0], np.array([0.0, 100.0]), 3.87)
    assert_encloses(res, ref)
    flat = small.simulate(300.0, [0.0, 100.0], 3.87)
    assert res.nominal[-1] - flat.nominal[-1] > 1e-3  # the pulse did something


def test_programme_per_scenario_rows_and_shaft_speed(ship):
    rpm = np.array([[70.0, 70.0, 120.0], [160.0, 160.0, 90.0]])
    prog = Programme([0.0, 100.0, 100.0], rpm_to_rev_per_s(rpm))
    t = np.linspace(0.0, 400.0, 81)
    res = ship.simulate(t=t, u0=[7.0, 16.0], shaft_speed=prog, reference=True)
    prop = ship.propeller
    for i, (before, after) in enumerate([(70.0, 120.0), (160.0, 90.0)]):
        def force(tt, u, mid, before=before, after=after):
            return float(prop.net_thrust(u, rpm_to_rev_per_s(before if mid < 100 else after)))

        ref = exact(ship, force, [100.0], t, [7.0, 16.0][i])
        assert_encloses(res, ref, row=i)
        assert_allclose(res.reference[i], ref, atol=1e-8)


def test_programme_refuses_bad_input():
    with pytest.raises(ParameterError, match="must not decrease"):
        Programme([0, 2, 1], [1, 2, 3])
    with pytest.raises(ParameterError, match="appears three times"):
        Programme([0, 1, 1, 1], [1, 2, 3, 4])
    with pytest.raises(ParameterError, match=r"shape \(3,\) or \(n, 3\)"):
        Programme([0, 1, 2], [1, 2])
    with pytest.raises(ParameterError, match="finite"):
        Programme([0, 1], [1, np.nan])


# -- feedback inside the compiled loop -------------------------------------------------


def test_njit_feedback_matches_the_python_callable_and_is_enclosed(ship):
    @numba.njit
    def law(t, u):
        return min(max(2e6 * (10.0 - u), 0.0), 1.5e6)

    def same(t, u):
        return np.clip(2e6 * (10.0 - u), 0.0, 1.5e6)

    t = np.linspace(0.0, 600.0, 121)
    u0 = np.array([0.5, 6.0, 13.0])
    compiled = ship.simulate(law, t, u0)
    python = ship.simulate(same, t, u0)
    assert_allclose(compiled.nominal, python.nominal, rtol=0, atol=1e-12)
    assert_allclose(compiled.lower, python.lower, rtol=0, atol=1e-12)
    for i, start in enumerate(u0):
        ref = exact(ship, lambda tt, u, mid: float(same(tt, u)), [], t, start)
        assert_encloses(compiled, ref, row=i)


def test_speed_feedback_runs_compiled_and_matches_its_own_law(ship):
    law = SpeedFeedback(ship, Programme([0, 200, 200], [8.0, 8.0, 12.0]), 3e6,
                        thrust_limits=(0.0, 1.6e6))
    t = np.linspace(0.0, 800.0, 161)
    compiled = ship.simulate(law, t, [2.0, 14.0])
    python = ship.simulate(lambda tt, u: law(tt, u), t, [2.0, 14.0])
    # the Python path sees the reference's jump and the law's saturation knee only
    # through its error control. The engine's own error allowance of a line is its
    # numerical margin (the bounds' margin, as the nominal's is not kept): the two runs
    # are within the sum of theirs (1.5e-6 m/s apart at most, on margins of 2.5e-6 and
    # 3.9e-6; 1e-6 held before the steps resumed after kinks)
    gap = np.abs(compiled.nominal - python.nominal)
    assert np.all(gap <= compiled.numerical_margin + python.numerical_margin), gap.max()
    for i, start in enumerate([2.0, 14.0]):
        ref = exact(ship, lambda tt, u, mid: float(law(mid if tt == mid else tt, u)) if
                    (tt < 200) == (mid < 200) else float(law(mid, u)), [200.0], t, start)
        assert_encloses(compiled, ref, row=i)


def test_the_feedforward_found_once_per_segment_is_the_stages_own(ship, small):
    """engine._feedforward (R_nom of a reference constant on a segment, found once) gives
    the speed feedback's thrust, and the step's cut at its saturation knees, to the bit,
    as evaluating it on every stage does; a moving reference is not cached."""
    rng = np.random.default_rng(3)
    cuts = 0
    for model in (ship, small):
        lo, hi = model.speed_range
        data, index = model.table.data, model.table.index
        kinks = model.table.kinks
        refs = np.concatenate([rng.uniform(lo, hi, 200), kinks, np.nextafter(kinks, hi)])
        for r in refs:
            on = (float(rng.uniform(0, 100)), float(r), 0.0, float(r), float(r))
            ff = engine._feedforward(engine.FORCE_FEEDBACK, data, index, on)
            params = np.array([rng.uniform(1e3, 1e6), -np.inf, np.inf])
            for u in rng.uniform(lo, hi, 3):
                cached = engine._feedback(data, index, params, float(r), float(u), ff)
                fresh = engine._feedback(data, index, params, float(r), float(u), np.nan)
                assert np.float64(cached).tobytes() == np.float64(fresh).tobytes()
            # and the step's cut at a saturation knee, with limits the demand crosses
            ffr = float(model.resistance(float(r)))
            limited = np.array([params[0], ffr - 0.3 * abs(ffr) - 1.0, ffr + 0.3 * abs(ffr)])
            times, values = np.array([0.0]), np.array([[float(r)]])
            for u0, u1 in rng.uniform(lo, hi, (3, 2)):
                args = (engine.FORCE_FEEDBACK, times, values, np.int64(0), np.int64(0),
                        limited, data, index, 0.0, float(u0), 1.0, float(u1))
                x = engine._saturation_fraction(*args, ff)
                assert x == engine._saturation_fraction(*args, np.nan)
                cuts += x < 1.0
        moving = (0.0, 5.0, 0.01, 5.0, 6.0)
        assert np.isnan(engine._feedforward(engine.FORCE_FEEDBACK, data, index, moving))
        assert np.isnan(engine._feedforward(engine.FORCE_PROGRAMME, data, index,
                                            (0.0, 5.0, 0.0, 5.0, 5.0)))
    assert cuts > 100  # steps that the knees cut: the comparison is not vacuous


# -- Python callables ---------------------------------------------------------------------


def test_python_callable_sees_floats_or_one_array_per_line(small):
    seen = []

    def thrust(tt, u):
        seen.append((np.shape(tt), np.shape(u)))
        return 900.0 + 0.0 * u

    small.simulate(thrust, [0.0, 1.0], 2.0)
    assert set(seen) == {((), ())}
    seen.clear()
    small.simulate(thrust, [0.0, 1.0], [2.0, 3.0, 4.0])
    assert set(seen) == {((3,), (3,))}


def test_scalar_only_callable_falls_back_with_a_warning(small):
    def thrust(tt, u):
        return 1200.0 if tt < 5.0 else 300.0  # needs one time at a time

    t = np.linspace(0.0, 10.0, 11)
    with pytest.warns(PerformanceWarning, match="np.where"):
        res = small.simulate(thrust, t, [1.0, 2.0])
    one = small.simulate(thrust, t, 1.0)
    assert_allclose(res.nominal[0], one.nominal, atol=1e-12)


def test_callable_errors_name_the_callable_and_the_time(small):
    def broken(tt, u):
        raise RuntimeError("sensor offline")

    with pytest.raises(ParameterError, match=r"broken.*sensor offline.*t = 0\.0 s"):
        small.simulate(broken, [0.0, 1.0], [1.0, 2.0])
    with pytest.raises(ParameterError, match="not a number"):
        small.simulate(lambda tt, u: "full ahead", [0.0, 1.0], 1.0)


def test_zero_scenarios_on_every_input_path(small):
    t = np.linspace(0.0, 5.0, 6)
    empty = np.array([])
    for thrust in (500.0, np.empty(0), np.empty((0, 6)), np.ones((1, 6)) * 500.0,
                   Programme([0, 1], [500, 900]), lambda tt, u: 500.0 + 0 * u):
        res = small.simulate(thrust, t, empty)
        assert res.nominal.shape == (0, 6) and res.exits == ()
        res = small.simulate(thrust, t, empty, outputs="summary")
        assert res.final.nominal.shape == (0,)


# -- the blend's fast path and model.step -------------------------------------------------


def test_piecewise_rational_blend_equals_the_generic_blend(ship, small):
    for model in (ship, small):
        lo, hi = model.speed_range
        u = np.unique(np.concatenate([np.linspace(lo - 1, hi + 1, 20001), model.table.kinks]))
        assert model.table.index[3] > 0  # trapezoids: the fast path is built
        for line in range(3):
            fast = blend.evaluate(model.table, u, line)
            generic = blend.evaluate(model.table, u, line, slope=True)[0]
            assert_allclose(fast, generic, rtol=1e-13, atol=1e-12 * np.max(np.abs(generic)))
        low, high = model.resistance_bounds(u[(u >= lo) & (u <= hi)])
        r = model.curve(u[(u >= lo) & (u <= hi)])
        assert np.all(low <= r * (1 + 1e-12) + 1e-12) and np.all(r <= high * (1 + 1e-12) + 1e-12)


def test_one_step_is_step_ones_speed_to_the_bit(ship, small):
    """engine.one_step (one Dormand-Prince step of the whole dt, accepted, crossing no
    kink, staying in the range) gives step_one's speed to the bit, and NaN in every
    other case: kinks in the step, rejections, exits through either end, steps longer
    than the first trial step, with currents and forces, on the general (Gaussian)
    blend, for all three lines; model.step and its array path agree with it there."""
    from fuzzyship.uncertainty import known_forcing_rows, line_rows

    gauss = SurgeModel(
        mass=1000.0, curve=PowerLaw(20.0, 2.0), speed_range=(0.0, 10.0), tolerance=0.2,
        regimes=[Regime("slow", Membership("gaussmf", (2.0, 2.0))),
                 Regime("fast", Membership("gaussmf", (8.0, 2.0)))])
    rng = np.random.default_rng(7)
    taken = handed_on = exits = 0
    for model in (ship, small, gauss):
        lo, hi = model.speed_range
        data, index = model.table.data, model.table.index
        first, atol = model.first_step, model.atol
        rows = line_rows(model)[0]
        f_max = float(model.curve(hi))
        kinks = model.table.kinks
        for _ in range(400):
            line = int(rng.integers(3))
            forced = rng.random() < 0.2  # a known disturbance and current
            d, c = (rng.normal(0, 0.05 * f_max), rng.uniform(-0.5, 0.5)) if forced \
                else (0.0, 0.0)
            row = np.array(known_forcing_rows(rows, d, c)[line] if forced else rows[line])
            u = rng.uniform(lo, hi) + c
            thrust = rng.uniform(-0.2, 1.2) * f_max  # beyond the range's ends too
            where = rng.random()
            if kinks.size and where < 0.3:  # just below or above a kink
                u = float(rng.choice(kinks)) + c + rng.normal(0, 1e-3)
                u = min(max(u, lo + c), hi + c)
            elif where < 0.5:  # at or near an end, pushed out through it
                top = rng.random() < 0.5
                u = (hi if top else lo) + c - (1 if top else -1) * abs(rng.normal(0, 1e-3))
                thrust = (2.0 if top else -1.0) * f_max
            dt = first * 10.0 ** rng.uniform(-4, 0.5)  # some longer than the first step
            if 0.5 <= where < 0.6 and not forced:
                # from an end, pushed out by a hair: past it by 1e-13 to 1e-5 of the range
                top = rng.random() < 0.5
                u = hi if top else lo
                dt = first * 10.0 ** rng.uniform(-3, 0)
                rest = -model.total_mass * model.derivative(0.0, u, 0.0,
                                                            blend.LINE_NAMES[line])
                push = model.total_mass * (hi - lo) * 10.0 ** rng.uniform(-13, -5) / dt
                thrust = rest + (push if top else -push)
            h0 = first if first < dt else dt
            whole = engine.step_one(data, index, line, row, thrust, dt, h0, engine.RTOL,
                                    atol, engine.MAX_STEPS, u, engine.no_user_force)
            alone = engine.one_step(data, index, line, row, thrust, dt, h0, engine.RTOL,
                                    atol, u, engine.no_user_force)
            exits += h0 >= dt and whole[2] < np.inf
            if alone != alone:
                handed_on += 1
                continue
            taken += 1
            assert whole[1:] == (0, np.inf, 0.0), (model.name, line, u, thrust, dt, whole)
            assert np.float64(alone).tobytes() == np.float64(whole[0]).tobytes(), (
                model.name, line, u, thrust, dt, alone, whole)
            name = blend.LINE_NAMES[line]
            kw = {"disturbance": d, "current": c} if forced else {}
            speed = min(max(alone, lo + c), hi + c)
            assert model.step(u, thrust, dt, name, **kw) == speed
            assert model.step(np.array([u, u]), thrust, dt, name, **kw)[1] == speed
    # every kind of case is there: shortcuts, hand-ons, and exits within one trial step
    assert taken > 300 and handed_on > 300 and exits > 50, (taken, handed_on, exits)


def test_step_is_adaptive_and_bounded_in_work(small):
    thrust = 800.0
    steady = small.equilibrium_speed(thrust)
    # 1e4 s is 2,000 time constants: the explicit method's stability, not accuracy,
    # sets the step there, and the work stays bounded
    assert small.step(1.0, thrust, 1e4) == pytest.approx(steady, rel=2e-9)  # rtol 1e-9
    # beyond MAX_STEPS the settled speed is returned: it brackets the equilibrium, which
    # an autonomous scalar solution cannot leave (engine.step_one)
    assert small.step(1.0, thrust, 1e12) == pytest.approx(steady, rel=2e-8)
    res = small.simulate(thrust, [0.0, 7.0], 1.0)
    assert small.step(1.0, thrust, 7.0) == pytest.approx(res.nominal[-1], abs=1e-9)
    both = small.step(np.array([1.0, 2.0]), np.array([thrust, 2 * thrust]), 7.0)
    assert both[0] == small.step(1.0, thrust, 7.0)
    with pytest.raises(ParameterError, match="dt must be finite"):
        small.step(1.0, thrust, 0.0)


def test_tiny_masses_and_long_horizons_are_refused_up_front(small):
    stiff = SurgeModel(mass=1e-6, curve=PowerLaw(20.0, 2.0), speed_range=(0.0, 10.0),
                       tolerance=0.2,
                       regimes=[Regime("all", Membership("trapmf", (0, 0, 10, 10)))])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(ParameterError, match="too fast for this horizon"):
            stiff.simulate(1.0, [0.0, 1e3], 1.0)


def test_outward_moves_at_least_one_ulp_and_at_most_two():
    rng = np.random.default_rng(7)
    v = np.concatenate([rng.uniform(-50.0, 50.0, 2000), 2.0 ** np.arange(-30, 30),
                        -(2.0 ** np.arange(-30, 30)), [0.0, 5e-324, -5e-324, 1e-310]])
    for w, toward in ((1.0, np.inf), (-1.0, -np.inf)):
        moved = engine.outward(v, w)
        one = np.nextafter(v, toward)
        two = np.nextafter(one, toward)
        assert np.all(moved * w >= one * w)
        assert np.all(moved * w <= two * w)
        # the compiled form used by the engine's widening pass rounds the same way
        assert engine._outward(float(v[3]), w) == moved[3]


def test_compiled_for_is_the_kernel_without_its_dispatch(ship):
    """engine.compiled_for gives the kernel's own machine code for those argument types:
    the same speed to the bit as the dispatched call, for every line (model.step's
    plain-float path calls it)."""
    from fuzzyship.uncertainty import line_rows

    rows = line_rows(ship)[0]
    lo, hi = ship.speed_range
    for line in range(3):
        row = np.array(rows[line], dtype=np.float64, order="C")
        args = (ship.table.data, ship.table.index, line, row, 2e5, 0.5, ship.first_step,
                engine.RTOL, ship.atol, 0.5 * (lo + hi), engine.no_user_force)
        direct = engine.compiled_for(engine.one_step, args)
        assert direct is not engine.one_step
        assert np.float64(direct(*args)).tobytes() == np.float64(
            engine.one_step(*args)).tobytes()
        assert ship.step(0.5 * (lo + hi), 2e5, 0.5, blend.LINE_NAMES[line]) == min(
            max(direct(*args), lo), hi)
