"""Tests of fuzzyship.montecarlo: many scenarios, chunked, lazy or on a cluster.

What is under test:

* **Bit for bit.** Every path (chunks in this process, lazy dask arrays computed with
  the threaded scheduler, a real two-process ``dask.distributed.LocalCluster``) gives
  exactly the numbers of one ``simulate`` over all scenarios, for every kind of thrust,
  per-scenario programmes included.
* **Members are enclosed.** With point parameters each scenario is one ship
  ``m du/dt = T - k R(u - c) + d``; its exact speed, from ``solve_ivp`` (DOP853, rtol
  1e-12) independently of the engine, lies between that scenario's bounds.
* **Clear refusals** naming the key, the scenario and the value.
"""

from __future__ import annotations

import dataclasses
import sys
import time
import warnings
from pathlib import Path

import numba
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import fuzzyship as fs
from fuzzyship import montecarlo
from fuzzyship.config import load_model
from fuzzyship.controllers import SpeedFeedback
from fuzzyship.errors import DomainError, DomainWarning, ParameterError
from fuzzyship.montecarlo import MonteCarloResult, draw_scenarios, monte_carlo
from fuzzyship.simulate import simulate
from fuzzyship.uncertainty import Uncertainty

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
SLACK = 1e-10


@pytest.fixture(scope="module")
def scenarios(ship):
    """1,000 container-ship members: start speed, constant thrust, k, m and d each."""
    rng = np.random.default_rng(7)
    n = 1000
    return {
        "u0": rng.uniform(0.0, 8.5, n),
        "thrust": rng.uniform(1e5, float(ship.curve(14.0)), n),
        "params": {"resistance_factor": rng.uniform(0.9, 1.1, n),
                   "mass": rng.uniform(2.1e7, 2.4e7, n),
                   "disturbance_force": rng.uniform(-5e4, 5e4, n)},
    }


T_SUMMARY = np.array([0.0, 1000.0])


def one_run(model, t, u0, thrust=None, shaft_speed=None, params=None, outputs="summary"):
    """The single-process reference: one simulate over all scenarios, point intervals."""
    unc = None if not params else Uncertainty(**{k: (v, v) for k, v in params.items()})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DomainWarning)
        return simulate(model, thrust, t, u0, shaft_speed=shaft_speed, outputs=outputs,
                        uncertainty=unc)


def assert_identical(mc: MonteCarloResult, res):
    """Every per-scenario number of ``mc`` equals that of the simulate result ``res``."""
    assert not mc.lazy
    for what in ("final", "minimum", "maximum"):
        ours, theirs = getattr(mc, what), getattr(res, what)
        if theirs is None:
            assert ours is None
            continue
        for a, b in zip(ours, theirs, strict=True):
            assert isinstance(a, np.ndarray)
            np.testing.assert_array_equal(a, b, strict=True)
    np.testing.assert_array_equal(mc.numerical_margin, res.numerical_margin, strict=True)
    np.testing.assert_array_equal(mc.steps, res.steps, strict=True)
    assert mc.exits == res.exits
    bad = {e.scenario for e in res.exits if e.trajectory != "nominal"}
    np.testing.assert_array_equal(mc.ok, [i not in bad for i in range(mc.n)])


# -- bit for bit ------------------------------------------------------------------------


@pytest.mark.parametrize("outputs", ["summary", "final"])
def test_chunks_in_process_equal_one_simulate(ship, scenarios, outputs):
    ref = one_run(ship, T_SUMMARY, scenarios["u0"], scenarios["thrust"],
                  params=scenarios["params"], outputs=outputs)
    mc = monte_carlo(ship, T_SUMMARY, **scenarios, outputs=outputs, chunk_size=170)
    assert_identical(mc, ref)
    assert mc.n == 1000 and mc.outputs == outputs and mc.all_ok
    np.testing.assert_array_equal(mc.inputs["mass"], scenarios["params"]["mass"])
    assert np.all(np.isinf(mc.exit_time)) and np.all(np.isnan(mc.exit_speed))


def test_every_kind_of_thrust_keeps_bit_identity(ship):
    """Constants, per-scenario samples and Programmes (their corners are shared by all
    scenarios of one run, so each chunk must get the same), shaft speeds, feedback, njit."""
    rng = np.random.default_rng(11)
    n, t = 300, np.linspace(0.0, 600.0, 13)
    u0 = rng.uniform(0.0, 8.5, n)
    samples = rng.uniform(0.0, 1.5e6, (n, t.size))
    samples[:200, 3:8] = np.linspace(1e5, 9e5, 5)  # straight where only some rows bend
    shaft = rng.uniform(0.5, 2.5, (n, t.size))  # [rev/s]
    shaft[:250, 2:6] = [2 / 3, 1.0, 4 / 3, 5 / 3]
    values = np.column_stack([np.full(n, 2e5), rng.uniform(2e5, 1e6, n), np.full(n, 5e5),
                              np.full(n, 8e5), 8e5 + 1e3 * (np.arange(n) > 250),
                              np.full(n, 1e6)])
    rows = fs.Programme([0.0, 100.0, 200.0, 200.0, 300.0, 500.0], values)  # with a jump

    @numba.njit
    def autopilot(tt, u):
        return min(max(2e6 * (10.0 - u), 0.0), 1.5e6)

    cases = [
        {"thrust": 9e5},
        {"thrust": samples},
        {"thrust": samples[:1]},
        {"thrust": rows},
        {"thrust": fs.Programme([0.0, 300.0, 300.0], [3e5, 3e5, 1.2e6])},
        {"shaft_speed": shaft},
        {"shaft_speed": rng.uniform(2 / 3, 2.5, n)},
        {"thrust": SpeedFeedback(ship, 9.0, 1e6, thrust_limits=(0.0, 1.5e6))},
        {"thrust": autopilot},
        {"thrust": lambda tt, u: 1.2e6 - 5e4 * u},
    ]
    for case in cases:
        ref = one_run(ship, t, u0, **case)
        assert_identical(monte_carlo(ship, t, u0=u0, chunk_size=70, **case), ref)


def test_exits_keep_their_scenario_numbers_and_warn_once(ship):
    n = 500
    u0 = np.linspace(0.0, 8.0, n)
    thrust = np.where(np.arange(n) % 97 == 3, 3e6, 8e5)  # these push past 17 m/s
    t = np.array([0.0, 2000.0])
    ref = one_run(ship, t, u0, thrust)
    with pytest.warns(DomainWarning, match="in 6 of 500 scenarios a bound left") as caught:
        mc = monte_carlo(ship, t, u0=u0, thrust=thrust, chunk_size=64)
    assert len(caught) == 1
    assert_identical(mc, ref)
    assert sorted({e.scenario for e in mc.exits}) == [3, 100, 197, 294, 391, 488]
    assert not mc.all_ok and int(np.count_nonzero(~mc.ok)) == 6
    np.testing.assert_array_equal(np.isfinite(mc.exit_time[1]), ~mc.ok)
    # a lazy run warns when it is computed (a user's review: it never did), and says
    # that a progress bar is dask's
    da = pytest.importorskip("dask.array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing while building the graph, but:
        with pytest.warns(UserWarning, match="progress=True shows nothing for a lazy"):
            lazy = monte_carlo(ship, t, u0=da.from_array(u0, chunks=100), thrust=thrust,
                               chunk_size=100, progress=True)
    with pytest.warns(DomainWarning, match="in 6 of 500 scenarios a bound left") as caught:
        done = lazy.compute(scheduler="threads")
    assert len(caught) == 1 and caught[0].filename == __file__
    assert_identical(done, ref)


@pytest.fixture
def chunk_runs(monkeypatch):
    """The first scenario of every chunk that runs, in the order they run."""
    runs = []
    real = montecarlo._run_chunk

    def counted(*args):
        runs.append(args[3])
        return real(*args)

    monkeypatch.setattr(montecarlo, "_run_chunk", counted)
    return runs


def test_lazy_dask_arrays_compute_nothing_until_asked(ship, scenarios, chunk_runs):
    da = pytest.importorskip("dask.array")
    runs = chunk_runs
    params = dict(scenarios["params"])
    params["mass"] = da.from_array(params["mass"], chunks=333)  # rechunked to chunk_size
    mc = monte_carlo(ship, T_SUMMARY, u0=da.from_array(scenarios["u0"], chunks=250),
                     thrust=scenarios["thrust"], params=params, chunk_size=300)
    assert mc.lazy and runs == []
    assert isinstance(mc.final.nominal, da.Array) and mc.final.nominal.shape == (1000,)
    assert mc.final.nominal.chunks == ((300, 300, 300, 100),)
    with pytest.raises(ParameterError, match=r"call result.compute\(\) first"):
        mc.exits  # noqa: B018
    done = mc.compute(scheduler="threads")
    assert sorted(runs) == [0, 300, 600, 900]  # every chunk once, for all the arrays
    ref = one_run(ship, T_SUMMARY, scenarios["u0"], scenarios["thrust"],
                  params=scenarios["params"])
    assert_identical(done, ref)
    assert isinstance(done.inputs["mass"], np.ndarray)
    # a single array computes on its own too
    np.testing.assert_array_equal(mc.final.upper.compute(scheduler="threads"),
                                  ref.final.upper)


def test_lazy_errors_name_the_scenario(ship):
    da = pytest.importorskip("dask.array")
    mass = np.full(100, 2.2e7)
    mass[57] = -1.0
    mc = monte_carlo(ship, T_SUMMARY, u0=da.zeros(100, chunks=25), thrust=1e6,
                     params={"mass": da.from_array(mass)}, chunk_size=25)
    with pytest.raises(ParameterError, match=r"params\['mass'\]\[57\] = -1.0 must be > 0"):
        mc.compute(scheduler="sync")


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        yield cluster, client


def test_local_cluster_equals_one_simulate(ship, scenarios, cluster, capsys):
    _, client = cluster
    tic = time.perf_counter()
    mc = monte_carlo(ship, T_SUMMARY, **scenarios, chunk_size=150, client=client,
                     progress=True)
    ref = one_run(ship, T_SUMMARY, scenarios["u0"], scenarios["thrust"],
                  params=scenarios["params"])
    assert_identical(mc, ref)
    assert "1.00k/1.00k" in capsys.readouterr().err  # tqdm's bar, by scenarios
    # lazy inputs with a client: computed on the cluster, which is the default scheduler
    da = pytest.importorskip("dask.array")
    lazy = monte_carlo(ship, T_SUMMARY, u0=da.from_array(scenarios["u0"]),
                       thrust=scenarios["thrust"], params=scenarios["params"],
                       chunk_size=250, client=client)
    assert lazy.lazy
    assert_identical(lazy.compute(), ref)
    # a per-scenario programme and an error raised on a worker
    t = np.linspace(0.0, 400.0, 9)
    samples = np.random.default_rng(2).uniform(0.0, 1.5e6, (200, t.size))
    assert_identical(monte_carlo(ship, t, u0=np.full(200, 3.0), thrust=samples,
                                 chunk_size=60, client=client),
                     one_run(ship, t, np.full(200, 3.0), samples))
    bad = np.full(200, 1e6)
    bad[130] = np.nan  # found by simulate, on the worker that runs scenarios 120-179
    with pytest.raises(ParameterError, match="in scenarios 120 to 179: thrust must be finite"):
        monte_carlo(ship, t, u0=np.full(200, 3.0), thrust=bad, chunk_size=60, client=client)
    assert time.perf_counter() - tic < 30


def test_cli_runs_on_a_scheduler(ship, cluster, tmp_path, capsys):
    from fuzzyship.cli import EXIT_OK, main

    local, _ = cluster
    out = tmp_path / "mc"
    code = main(["montecarlo", str(CONFIGS / "container_ship.yaml"), "-n", "300", "-o",
                 str(out), "--scheduler", local.scheduler_address, "--chunk-size", "100",
                 "--no-progress"])
    captured = capsys.readouterr()
    assert code == EXIT_OK, captured.err
    assert f"on {local.scheduler_address}" in captured.out
    rows = np.loadtxt(out / "montecarlo.csv", delimiter=",", skiprows=1)
    assert rows.shape[0] == 300


# -- members of the family --------------------------------------------------------------


def exact_final(model, u0, thrust, t_end, *, k=1.0, m=None, c=0.0, d=0.0):
    """Final, smallest and largest exact speed of ``m du/dt = T - k R(u - c) + d``."""
    m = model.total_mass if m is None else m
    curve = model.curve

    def rhs(tt, y):
        return [(thrust - k * float(curve(y[0] - c)) + d) / m]

    sol = solve_ivp(rhs, (0.0, t_end), [u0], method="DOP853", rtol=1e-12, atol=1e-13,
                    dense_output=True)
    assert sol.status == 0, sol.message
    u = sol.sol(np.linspace(0.0, t_end, 2001))[0]
    return float(sol.y[0, -1]), float(u.min()), float(u.max())


def test_point_parameters_enclose_each_members_exact_speed(boat):
    rng = np.random.default_rng(3)
    n = 6
    u0 = rng.uniform(-1.0, 4.0, n)
    thrust = rng.uniform(0.0, 1200.0, n)
    params = {"resistance_factor": rng.uniform(0.8, 1.2, n),
              "mass": rng.uniform(1000.0, 1200.0, n),
              "current": rng.uniform(-0.4, 0.4, n),
              "disturbance_force": rng.uniform(-30.0, 30.0, n)}
    mc = monte_carlo(boat, [0.0, 60.0], u0=u0, thrust=thrust, params=params, chunk_size=4)
    assert mc.all_ok
    for i in range(n):
        final, low, high = exact_final(
            boat, u0[i], thrust[i], 60.0, k=params["resistance_factor"][i],
            m=params["mass"][i], c=params["current"][i], d=params["disturbance_force"][i])
        slack = SLACK * max(1.0, abs(final))
        assert mc.final.lower[i] - slack <= final <= mc.final.upper[i] + slack
        assert mc.minimum.lower[i] - slack <= low and high <= mc.maximum.upper[i] + slack
        # a point interval: the nominal is that member's TS model, inside the band
        assert abs(mc.final.nominal[i] - final) <= mc.final.upper[i] - mc.final.lower[i]


def test_interval_parameters_enclose_the_corners(boat):
    n = 3
    k_lo, k_hi = np.array([0.8, 0.9, 1.0]), np.array([0.9, 1.1, 1.3])
    m_lo, m_hi = np.full(n, 1000.0), np.array([1000.0, 1100.0, 1250.0])
    mc = monte_carlo(boat, [0.0, 40.0], u0=1.0, thrust=np.array([500.0, 800.0, 1100.0]),
                     params={"resistance_factor": (k_lo, k_hi), "mass": (m_lo, m_hi)})
    assert mc.n == n and set(mc.inputs) >= {"resistance_factor_low", "mass_high"}
    for i in range(n):
        for k in (k_lo[i], k_hi[i]):
            for m in (m_lo[i], m_hi[i]):
                final, _, _ = exact_final(boat, 1.0, mc.inputs["thrust"][i], 40.0, k=k, m=m)
                assert mc.final.lower[i] - SLACK * final <= final
                assert final <= mc.final.upper[i] + SLACK * final


def test_keys_not_given_keep_the_models_intervals(boat):
    family = dataclasses.replace(boat, uncertainty={"resistance_factor": (0.9, 1.1),
                                                    "mass": (1000.0, 1200.0)})
    mass = np.array([1000.0, 1100.0, 1200.0])
    mc = monte_carlo(family, [0.0, 30.0], u0=np.ones(3), thrust=700.0,
                     params={"mass": mass})
    full = simulate(family, 700.0, [0.0, 30.0], np.ones(3), outputs="summary",
                    uncertainty=Uncertainty(resistance_factor=(0.9, 1.1), mass=(mass, mass)))
    assert_identical(mc, full)


# -- drawing scenarios ------------------------------------------------------------------


def test_draw_scenarios_inside_the_range_and_the_family(boat):
    family = dataclasses.replace(boat, uncertainty={"resistance_factor": (0.9, 1.1),
                                                    "current": (-0.3, 0.2)})
    drawn = draw_scenarios(family, 2000, seed=1)
    assert np.all((drawn["u0"] >= -3.0) & (drawn["u0"] <= 3.5))
    assert np.all((drawn["thrust"] >= 0.0) & (drawn["thrust"] <= float(boat.curve(9.0))))
    assert set(drawn["params"]) == {"resistance_factor", "current"}
    assert np.all(np.abs(drawn["params"]["resistance_factor"] - 1.0) <= 0.1)
    again = draw_scenarios(family, 2000, seed=1, u0=2.0)
    np.testing.assert_array_equal(again["thrust"], drawn["thrust"])
    assert np.all(again["u0"] == 2.0)
    mc = monte_carlo(family, [0.0, 30.0], **draw_scenarios(family, 50, seed=2))
    assert mc.n == 50
    # a propeller's intervals are drawn too: one member each for a shaft-speed run (a
    # hostile review: leaving them out made every scenario carry the whole interval)
    ship = load_model(Path(__file__).parents[1] / "configs" / "container_ship_uncertain.yaml")
    other = draw_scenarios(ship, 20, seed=1)["params"]
    assert {"wake_fraction", "thrust_deduction"} <= set(other)
    with pytest.raises(ParameterError, match="positive integer"):
        draw_scenarios(family, 0)


def test_drawn_shaft_speeds_are_members_of_the_propeller_s_intervals_and_enclosed():
    # `fuzzyship montecarlo --rpm`: a shaft speed per scenario instead of a thrust, and
    # the wake and thrust-deduction intervals drawn with the others
    ship = load_model(CONFIGS / "container_ship_uncertain.yaml")
    drawn = draw_scenarios(ship, 30, seed=5, shaft_speed=(1.2, 2.4))
    assert "thrust" not in drawn and set(drawn) == {"u0", "shaft_speed", "params"}
    assert np.all((drawn["shaft_speed"] >= 1.2) & (drawn["shaft_speed"] <= 2.4))
    as_thrust = draw_scenarios(ship, 30, seed=5)  # the other draws as they were
    np.testing.assert_array_equal(as_thrust["u0"], drawn["u0"])
    for key, value in as_thrust["params"].items():
        np.testing.assert_array_equal(drawn["params"][key], value, err_msg=key)
    fixed = draw_scenarios(ship, 3, seed=5, shaft_speed=2.0)["shaft_speed"]
    np.testing.assert_array_equal(fixed, [2.0, 2.0, 2.0])
    # each member's bounds enclose its exact speed (solve_ivp, rtol 1e-11)
    mc = monte_carlo(ship, [0.0, 300.0], **drawn, outputs="summary")
    assert mc.all_ok and np.all(mc.rigorous)
    p = drawn["params"]
    for i in range(0, 30, 6):
        prop = dataclasses.replace(ship.propeller, wake_fraction=p["wake_fraction"][i],
                                   thrust_deduction=p["thrust_deduction"][i])
        k, m, c, n = (p["resistance_factor"][i], p["mass"][i], p["current"][i],
                      drawn["shaft_speed"][i])

        def rhs(_, y, prop=prop, k=k, m=m, c=c, n=n):
            return [(float(prop.net_thrust(y[0] - c, n)) - k * float(ship.curve(y[0] - c))) / m]

        exact = solve_ivp(rhs, (0.0, 300.0), [drawn["u0"][i]], method="DOP853", rtol=1e-11,
                          atol=1e-12).y[0, -1]
        assert mc.final.lower[i] - SLACK <= exact <= mc.final.upper[i] + SLACK, i
    for kwargs, match in (({"shaft_speed": (2.0, 1.0)}, "low <= high"),
                          ({"shaft_speed": (1.0, 3.0)}, "exceeds max_shaft_speed"),
                          ({"shaft_speed": 1.0, "thrust": 1e5}, "not both"),
                          ({"shaft_speed": (1.0, 2.0, 3.0)}, "one value or")):
        with pytest.raises(ParameterError, match=match):
            draw_scenarios(ship, 3, **kwargs)
    with pytest.raises(ParameterError, match="needs a propeller"):
        draw_scenarios(load_model(CONFIGS / "cybership2.yaml"), 3, shaft_speed=1.0)


# -- what is refused ----------------------------------------------------------------------


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"u0": np.zeros(5), "thrust": np.ones(4)},
     r"thrust has 4 values, but u0 has 5"),
    ({"u0": np.zeros(5), "params": {"mass": np.full(6, 1100.0)}},
     r"params\['mass'\] has 6 values, but u0 has 5"),
    ({"u0": np.zeros(3), "params": {"mas": np.ones(3)}},
     r"unknown params key 'mas' \(did you mean 'mass'\?\)"),
    ({"u0": np.zeros(3), "params": {"mass": [1100.0, np.nan, 1100.0]}},
     r"params\['mass'\]\[1\] = nan must be finite"),
    ({"u0": np.zeros(3), "params": {"resistance_factor": [1.0, 1.0, -0.5]}},
     r"params\['resistance_factor'\]\[2\] = -0.5 must be > 0"),
    ({"u0": np.zeros(2), "params": {"mass": (np.array([1100.0, 1200.0]), 1150.0)}},
     r"params\['mass'\]\[1\] = \(1200.0, 1150.0\) is inverted"),
    ({"u0": np.zeros(3), "params": {"wake_fraction": np.full(3, 0.1)}},
     "wake_fraction needs a propeller"),
    ({"u0": np.zeros(3), "params": {"mass": (1.0, 2.0, 3.0)}},
     r"params\['mass'\] as a tuple must be an interval"),
    ({"u0": np.zeros(3), "params": [("mass", 1.0)]}, "params must be a mapping"),
    ({"u0": 1.0}, r"u0 must have shape \(n,\)"),
    ({"u0": np.zeros((2, 2))}, r"u0 must be a number or one value per scenario"),
    ({"u0": np.zeros(3), "thrust": np.ones((3, 4))}, r"got shape \(3, 4\)"),
    ({"u0": np.zeros(3), "outputs": "all"}, "outputs must be 'summary' or 'final'"),
    ({"u0": np.zeros(3), "chunk_size": 0}, "chunk_size must be a positive integer"),
    ({"u0": np.zeros(3), "client": "tcp://x:1"}, "client must be a dask.distributed.Client"),
])
def test_bad_input_is_refused_clearly(boat, kwargs, match):
    kwargs = {"thrust": 500.0, **kwargs}
    with pytest.raises(ParameterError, match=match):
        monte_carlo(boat, [0.0, 10.0], **kwargs)


def test_values_outside_the_models_family_are_refused(boat):
    family = dataclasses.replace(boat, uncertainty={"mass": (1000.0, 1200.0)})
    with pytest.raises(ParameterError, match=r"params\['mass'\]\[1\] = 1300.0 lies outside "
                                             r"the model's uncertainty interval mass = "
                                             r"\[1000.0, 1200.0\]"):
        monte_carlo(family, [0.0, 10.0], u0=np.zeros(2), thrust=500.0,
                    params={"mass": [1100.0, 1300.0]})


def test_a_current_from_astern_needs_starts_above_it(ship):
    """Without an astern range, u - c must not start below 0: refused up front, with the
    enclosing interval in the message rather than n values."""
    current = np.array([0.2, 0.3, 0.1])
    mc = monte_carlo(ship, [0.0, 50.0], u0=np.array([1.0, 2.0, 3.0]), thrust=5e5,
                     params={"current": current})
    assert mc.all_ok
    with pytest.raises(ParameterError, match=r"current = \[0.1, 0.3\] m/s makes the speed"):
        monte_carlo(ship, [0.0, 50.0], u0=np.array([1.0, 0.2, 3.0]), thrust=5e5,
                    params={"current": current})


def test_a_chunk_error_names_its_scenarios(boat):
    u0 = np.zeros(10)
    u0[7] = 50.0
    with pytest.raises(DomainError, match="u0 = 50.0 m/s is outside"):
        monte_carlo(boat, [0.0, 10.0], u0=u0, thrust=500.0, chunk_size=3)


def test_missing_optional_packages_name_the_extra(boat, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import fails
    with pytest.raises(ImportError, match=r'pip install "fuzzyship\[scale\]"'):
        monte_carlo(boat, [0.0, 10.0], u0=np.zeros(2), thrust=500.0, client=object())


# -- table and plot -------------------------------------------------------------------------


def test_table_columns_and_plot(boat, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from fuzzyship import plot

    rng = np.random.default_rng(0)
    mc = monte_carlo(boat, [0.0, 20.0], u0=rng.uniform(0, 3, 200),
                     thrust=rng.uniform(0, 1500, 200),
                     params={"mass": rng.uniform(1000, 1200, 200)})
    cols = mc.table()
    assert list(cols)[:4] == ["scenario", "u0_m_s", "thrust_N", "mass_kg"]
    assert list(cols)[-3:] == ["numerical_margin_m_s", "ok", "rigorous"]
    assert "max_upper_m_s" in cols and all(len(v) == 200 for v in cols.values())
    fig, ax = plot.new_figure()
    art = mc.plot(ax=ax, bins=20)
    assert len(art["nominal"]) == 20 and len(art["edges"]) == 21
    assert {"lower", "upper"} <= set(art)
    assert ax.get_xlabel().startswith("final speed")
    path = plot.save_montecarlo_figure(mc, tmp_path / "mc.png")
    assert path.stat().st_size > 1000
    with pytest.raises(ParameterError, match="bins"):
        mc.plot(ax=ax, bins=0)
    # in knots: the same bins, scaled, and the axis says so
    fig, ax = plot.new_figure()
    knots = mc.plot(ax=ax, bins=20, speed_unit="knots")
    np.testing.assert_allclose(knots["edges"], art["edges"] / (1852.0 / 3600.0), rtol=1e-12)
    assert ax.get_xlabel().endswith("[knots]")


def test_a_callable_s_jumps_are_declared_and_its_rigour_is_reported(ship):
    # a user's review: a pulse between the outputs missed the exact speed while every
    # scenario said ok, monte_carlo took no breakpoints, and its result had no rigour
    import numba
    from scipy.integrate import solve_ivp

    hold = float(ship.curve(8.0))

    @numba.njit
    def pulse(t, u):
        return hold + (2e7 if 300.0 <= t < 301.0 else 0.0)

    bare = monte_carlo(ship, [0.0, 1000.0], u0=np.full(4, 8.0), thrust=pulse)
    assert not np.any(bare.rigorous) and bare.rigour.startswith("user callable")
    assert "0 rigorous" in repr(bare)
    mc = monte_carlo(ship, [0.0, 1000.0], u0=np.full(4, 8.0), thrust=pulse,
                     breakpoints=[300.0, 301.0], chunk_size=3)
    m = ship.total_mass
    exact = 8.0
    peak = 0.0
    # each piece with its own constant thrust: no stage sees the other side of a jump
    for a, b in ((0.0, 300.0), (300.0, 301.0), (301.0, 1000.0)):
        force = pulse(0.5 * (a + b), 0.0)
        sol = solve_ivp(lambda s, y, force=force: [(force - float(ship.curve(y[0]))) / m],
                        (a, b), [exact], method="DOP853", rtol=1e-11, atol=1e-12)
        exact = sol.y[0, -1]
        peak = max(peak, sol.y[0].max())
    assert np.all(mc.ok)
    assert np.all(mc.final.lower <= exact) and np.all(exact <= mc.final.upper)
    assert np.all(mc.maximum.upper >= peak)
    # simulate's own answer, for one call over all scenarios
    one = ship.simulate(pulse, [0.0, 1000.0], np.full(4, 8.0), breakpoints=[300.0, 301.0],
                        outputs="summary")
    np.testing.assert_array_equal(mc.final.upper, one.final.upper)
    assert mc.rigour == one.rigour


def test_chunk_messages_number_scenarios_over_the_whole_run():
    assert montecarlo._renumbered("the lower bound of scenario 3 took a step", 200) == \
        "the lower bound of scenario 203 took a step"
    assert montecarlo._renumbered("scenario 3", 0) == "scenario 3"
    assert montecarlo._joined_reasons(["", "a", "a", "b"]) == "a; b"


def test_a_closed_client_is_refused_by_name(ship):
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                       dashboard_address=":0")
    client = distributed.Client(cluster)
    client.close()
    cluster.close()
    with pytest.raises(ParameterError, match="is closed: pass an open"):
        monte_carlo(ship, [0.0, 10.0], u0=np.full(2, 5.0), thrust=4e5, client=client)


def test_interval_arrays_of_an_ambiguous_or_wrong_shape_are_refused(ship):
    # a user's review: with n == 2, (2, 2) was silently read as rows (low, high)
    u0 = np.full(2, 5.0)
    with pytest.raises(ParameterError, match=r"shape \(2, 2\) is ambiguous.*give a tuple"):
        monte_carlo(ship, [0.0, 10.0], u0=u0, thrust=4e5,
                    params={"resistance_factor": [[0.90, 0.95], [1.05, 1.10]]})
    ok = monte_carlo(ship, [0.0, 10.0], u0=u0, thrust=4e5,
                     params={"resistance_factor": (np.array([0.90, 0.95]),
                                                   np.array([1.05, 1.10]))})
    assert ok.inputs["resistance_factor_low"].tolist() == [0.90, 0.95]
    with pytest.raises(ParameterError, match=r"rows \(low, high\) of shape \(2, n\), or a "
                                             r"tuple \(low, high\); got shape \(3, 2\)"):
        monte_carlo(ship, [0.0, 10.0], u0=np.full(3, 5.0), thrust=4e5,
                    params={"resistance_factor": np.array([[0.9, 1.1]] * 3)})


def test_a_lazy_run_s_rigour_is_computed_with_its_arrays_once(ship, chunk_runs):
    # a maintainer's review: the chunks' delayed reasons, beside the arrays, made an
    # optimised compute run every chunk twice
    dask = pytest.importorskip("dask")
    da = pytest.importorskip("dask.array")
    runs = chunk_runs

    @numba.njit
    def thrust(t, u):
        return 4e5

    u0 = np.linspace(2.0, 8.0, 40)
    lazy = monte_carlo(ship, [0.0, 100.0], u0=da.from_array(u0, chunks=20), thrust=thrust,
                       chunk_size=20)
    done = lazy.compute(scheduler="threads")
    assert sorted(runs) == [0, 20]
    runs.clear()
    dask.compute(lazy.final, lazy.rigour, scheduler="threads")
    assert sorted(runs) == [0, 20]
    eager = monte_carlo(ship, [0.0, 100.0], u0=u0, thrust=thrust, chunk_size=20)
    assert done.rigour == eager.rigour and done.rigour.startswith("user callable")
    assert not np.any(done.rigorous) and not np.any(eager.rigorous)


def test_a_lazy_run_of_no_scenarios_is_empty(ship):
    # a hostile review: a dask u0 of length 0 crashed in zip()
    da = pytest.importorskip("dask.array")
    done = monte_carlo(ship, [0.0, 10.0], u0=da.zeros(0, chunks=5), thrust=4e5).compute()
    assert done.n == 0 and done.final.nominal.shape == (0,) and done.rigour == ""
