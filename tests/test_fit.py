"""Tests of fuzzyship.fit (resistance and mass from speed trials) and fuzzyship.records.

The trials are synthetic: a known ship is simulated by an independent reference
(``solve_ivp`` DOP853 at rtol 1e-12, restarted at every corner of the true input
programme), then sampled with 0.02 m/s Gaussian speed noise (seeded) and, for shaft
speed, rpm rounded to whole rpm. The fit never sees the true programme: it joins the
rounded samples linearly. Tolerances: coefficient 2 % (relative, a force), exponent
0.05 (absolute), mass 2 % (relative); and every 95 % interval must contain the truth.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate

import fuzzyship as fs
from fuzzyship.errors import ConfigError, ParameterError
from fuzzyship.fit import MIN_EXTRA_SAMPLES, TrialFit, TrialRun, fit_trial, simulate_run
from fuzzyship.propulsion import rev_per_s_to_rpm, rpm_to_rev_per_s
from fuzzyship.records import RecordError, read_trial, read_trials, write_trial

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
NOISE = 0.02  # [m/s] standard deviation of the speed noise


# -- synthetic trials -------------------------------------------------------------


def reference_speed(times, u0, curve, mass, programme, thrust_of):
    """Exact speed of ``m du/dt = thrust_of(u, x(t)) - R(u)`` at ``times``.

    ``programme = (corner times, values)`` is the true, piecewise-linear input x(t)
    (thrust [N] or shaft speed [rpm]); the integration restarts at each corner.
    """
    tp, xp = programme

    def rhs(t, y):
        return [(float(thrust_of(y[0], float(np.interp(t, tp, xp)))) - float(curve(y[0])))
                / mass]

    corners = sorted({times[0], times[-1], *[c for c in tp if times[0] < c < times[-1]]})
    out = np.empty_like(times)
    y = u0
    for a, b in zip(corners[:-1], corners[1:], strict=True):
        inside = (times >= a) & (times <= b)
        sol = integrate.solve_ivp(rhs, (a, b), [y], method="DOP853", rtol=1e-12, atol=1e-12,
                                  t_eval=times[inside], dense_output=True)
        out[inside] = sol.y[0]
        y = float(sol.sol(b)[0])
    return out, np.interp(times, tp, xp)


@pytest.fixture(scope="module")
def container():
    return fs.load_model(CONFIGS / "container_ship.yaml")


# Container ship runs: (name, u0 [m/s], rpm programme (times [s], rpm), duration [s])
CONTAINER_RUNS = [
    ("accelerate to 120 rpm", 0.0, ([0.0, 60.0], [0.0, 120.0]), 1200.0),
    ("70 to 160 rpm", 7.33, ([0.0, 100.0, 160.0], [70.0, 70.0, 160.0]), 1200.0),
    ("coast-down", 12.5, ([0.0], [0.0]), 1200.0),
    ("crash stop -80 rpm", 12.5, ([0.0, 20.0], [0.0, -80.0]), 240.0),
]
CONTAINER_SEED = 1


@pytest.fixture(scope="module")
def container_runs(container):
    """Four rpm runs of the container ship, sampled every 2 s, rpm rounded to 1 rpm."""
    prop = container.propeller
    rng = np.random.default_rng(CONTAINER_SEED)
    runs = []
    for name, u0, programme, duration in CONTAINER_RUNS:
        t = np.arange(0.0, duration + 1.0, 2.0)
        u, rpm = reference_speed(t, u0, container.curve, container.total_mass, programme,
                                 lambda u, r: prop.net_thrust(u, rpm_to_rev_per_s(r)))
        runs.append(TrialRun(t, u + rng.normal(0.0, NOISE, t.size),
                             shaft_speed=rpm_to_rev_per_s(np.round(rpm)), name=name))
    return runs


@pytest.fixture(scope="module")
def container_fit(container, container_runs):
    return fit_trial(container_runs, propeller=container.propeller, u0="fit")


BOAT = fs.PowerLaw(20.0, 2.4)  # [N], exponent 2.4: not the quadratic default
BOAT_MASS = 1100.0  # [kg]
# thrust runs: (name, u0 [m/s], thrust programme (times [s], N), duration [s])
BOAT_RUNS = [
    ("accelerate 800 N", 0.0, ([0.0, 2.0], [0.0, 800.0]), 40.0),
    ("accelerate 300 N", 1.0, ([0.0, 2.0], [0.0, 300.0]), 40.0),
    ("coast-down", 4.6, ([0.0], [0.0]), 60.0),
    ("stop -500 N", 4.6, ([0.0, 2.0], [0.0, -500.0]), 8.0),
]
BOAT_SEED = 2


def boat_runs(curve=BOAT, seed=BOAT_SEED, specs=BOAT_RUNS, dt=0.2):
    rng = np.random.default_rng(seed)
    runs = []
    for name, u0, programme, duration in specs:
        t = np.arange(0.0, duration + dt / 2, dt)
        u, thrust = reference_speed(t, u0, curve, BOAT_MASS, programme, lambda u, f: f)
        runs.append(TrialRun(t, u + rng.normal(0.0, NOISE, t.size), thrust=thrust, name=name))
    return runs


@pytest.fixture(scope="module")
def boat_fit():
    return fit_trial(boat_runs(), u0="fit")


def assert_recovers(fit, coefficient, exponent, mass=None, *, cover=True):
    p = fit.parameters
    np.testing.assert_allclose(p["coefficient"], coefficient, rtol=0.02, err_msg="coefficient")
    np.testing.assert_allclose(p["exponent"], exponent, atol=0.05, rtol=0, err_msg="exponent")
    truth = {"coefficient": coefficient, "exponent": exponent}
    if mass is not None:
        np.testing.assert_allclose(p["mass"], mass, rtol=0.02, err_msg="mass")
        truth["mass"] = mass
    if cover:
        for name, value in truth.items():
            low, high = fit.confidence_intervals[name]
            assert low <= value <= high, f"95 % interval of {name} {low, high} misses {value}"


# -- recovery ---------------------------------------------------------------------


def test_container_ship_from_rpm_runs(container, container_fit):
    fit = container_fit
    assert isinstance(fit, TrialFit) and fit.success, fit.message
    assert_recovers(fit, 6632.8, 2.0, container.total_mass)
    assert isinstance(fit.curve, fs.PowerLaw)
    assert fit.curve.coefficient == fit.parameters["coefficient"]
    assert fit.mass == fit.parameters["mass"]
    # the noise is all that is left
    np.testing.assert_allclose(fit.residual, NOISE, rtol=0.1)
    assert len(fit.run_residuals) == 4 and max(fit.run_residuals) < 1.2 * NOISE
    assert fit.parameter_names == ("coefficient", "exponent", "mass", "u0[0]", "u0[1]",
                                   "u0[2]", "u0[3]")
    np.testing.assert_allclose(fit.initial_speeds, [0.0, 7.33, 12.5, 12.5], atol=0.02)


def test_container_ship_first_sample_as_initial_speed(container, container_runs):
    # each run starts at its (noisy) first sample; the estimates are as good, but that
    # noise is not in the model, so the intervals are not checked
    fit = fit_trial(container_runs, propeller=container.propeller, u0=None)
    assert fit.success
    assert_recovers(fit, 6632.8, 2.0, container.total_mass, cover=False)
    assert not any(name.startswith("u0") for name in fit.parameters)
    assert fit.initial_speeds == tuple(float(r.speed[0]) for r in container_runs)
    assert fit.degrees_of_freedom == sum(r.time.size - 1 for r in container_runs) - 3


def test_boat_from_thrust_runs(boat_fit):
    assert boat_fit.success, boat_fit.message
    assert_recovers(boat_fit, 20.0, 2.4, BOAT_MASS)


def test_known_mass_is_not_fitted(container, container_runs):
    fit = fit_trial(container_runs[1:3], propeller=container.propeller, mass=container.total_mass,
                    u0="fit")
    assert "mass" not in fit.parameters and fit.mass == container.total_mass
    assert_recovers(fit, 6632.8, 2.0)


def test_coast_downs_fix_only_r_over_m():
    coast = [r for r in boat_runs() if r.name in ("coast-down", "stop -500 N")][:1]
    with pytest.raises(ParameterError, match=r"mass cannot be fitted .* R\(u\)/m.*mass="):
        fit_trial(coast)
    fit = fit_trial(coast, mass=BOAT_MASS, u0="fit")
    assert_recovers(fit, 20.0, 2.4)


def test_steady_runs_do_not_identify_the_mass():
    # noise-free runs at equilibrium: no transient, so du/dlnm = 0 and J loses rank
    t = np.arange(0.0, 30.0, 0.5)
    runs = [TrialRun(t, np.full(t.size, u), thrust=float(BOAT(u))) for u in (2.0, 4.0)]
    fit = fit_trial(runs, u0=None)  # noise-free starts: the only direction lost is the mass
    assert not fit.success
    assert "rank-deficient" in fit.message and "'mass'" in fit.message
    assert fit.standard_errors["mass"] == np.inf


def test_a_ships_steady_run_says_the_mass_is_not_identified():
    # a new user's first trial: a heavy ship at a steady 5 m/s, with noise. The
    # integrated equation gives no mass, and a start at 1 kg made the ODE so stiff
    # that the fit all but stopped; it now starts at a time constant of the run's
    # length and says what the data do not identify
    t = np.linspace(0.0, 1200.0, 601)
    u = 5.0 + np.random.default_rng(0).normal(0.0, 0.02, t.size)
    fit = fit_trial(t, u, thrust=165820.0)
    assert not fit.success and "'mass'" in fit.message
    assert fit.standard_errors["mass"] == np.inf


def test_quadratic_law():
    truth = fs.PowerLaw(20.0, 2.0)
    fit = fit_trial(boat_runs(truth, seed=3), law="quadratic", mass=BOAT_MASS, u0="fit")
    assert set(fit.parameters) == {"coefficient", "u0[0]", "u0[1]", "u0[2]", "u0[3]"}
    assert fit.curve.exponent == 2.0
    np.testing.assert_allclose(fit.parameters["coefficient"], 20.0, rtol=0.02)
    low, high = fit.confidence_intervals["coefficient"]
    assert low <= 20.0 <= high


def test_wrong_law_shows_in_the_residual(boat_fit):
    # a quadratic fitted to the exponent-2.4 boat leaves a residual far above the noise
    fit = fit_trial(list(boat_fit.runs), law="quadratic", u0="fit")
    assert fit.residual > 3 * boat_fit.residual


def test_polynomial_law():
    # CyberShip II-like surge damping, R = 0.7225 u + 1.3274 u|u| + 5.8664 u^3 [N]
    truth = fs.PolynomialResistance((0.7225, 1.3274, 5.8664))
    specs = [("accelerate 6 N", 0.0, ([0.0, 1.0], [0.0, 6.0]), 30.0),
             ("accelerate 2 N", 0.2, ([0.0, 1.0], [0.0, 2.0]), 30.0),
             ("coast-down", 1.0, ([0.0], [0.0]), 30.0)]
    rng = np.random.default_rng(4)
    runs = []
    for name, u0, programme, duration in specs:
        t = np.arange(0.0, duration + 0.05, 0.1)
        u, thrust = reference_speed(t, u0, truth, 25.8, programme, lambda u, f: f)
        runs.append(TrialRun(t, u + rng.normal(0.0, 0.005, t.size), thrust=thrust, name=name))
    fit = fit_trial(runs, law="polynomial", degree=3, u0="fit")
    assert isinstance(fit.curve, fs.PolynomialResistance)
    assert fit.parameter_names[:4] == ("c1", "c2", "c3", "mass")
    speeds = np.linspace(0.1, 0.9, 9)  # [m/s] the range the runs cover
    np.testing.assert_allclose(fit.curve(speeds), truth(speeds), rtol=0.02)
    np.testing.assert_allclose(fit.mass, 25.8, rtol=0.02)
    for k, c in enumerate(truth.coefficients, 1):
        low, high = fit.confidence_intervals[f"c{k}"]
        assert low <= c <= high, f"c{k}"


# -- inputs in several forms ------------------------------------------------------


def test_arrays_per_run_match_trial_runs(boat_fit):
    runs = boat_fit.runs
    fit = fit_trial([r.time for r in runs], [r.speed for r in runs],
                    thrust=[r.thrust for r in runs], u0="fit")
    for name, value in boat_fit.parameters.items():
        np.testing.assert_allclose(fit.parameters[name], value, rtol=1e-9, err_msg=name)


def test_single_run_arrays_and_constant_thrust():
    run = boat_runs()[2]  # coast-down
    fit = fit_trial(run.time, run.speed, thrust=0.0, mass=BOAT_MASS, u0="fit")
    same = fit_trial(run, mass=BOAT_MASS, u0="fit")
    np.testing.assert_allclose(fit.parameters["exponent"], same.parameters["exponent"],
                               rtol=1e-12)


def test_deprecated_rpm_and_shaft_speed_agree(container, container_runs):
    run = container_runs[0]
    rpm = rev_per_s_to_rpm(run.shaft_speed)
    kw = dict(propeller=container.propeller, mass=container.total_mass)
    with pytest.warns(FutureWarning, match=r"rpm= \[rev/min\] is deprecated: pass "
                                           r"shaft_speed=rpm/60 \[rev/s\]"):
        a = fit_trial(run.time, run.speed, rpm=rpm, **kw)
    b = fit_trial(run.time, run.speed, shaft_speed=run.shaft_speed, **kw)
    assert a.parameters == pytest.approx(b.parameters, rel=1e-9)


def test_simulate_reproduces_the_fit(container, container_fit):
    sims = container_fit.simulate()
    assert len(sims) == 4
    res = container_fit.residuals()
    rms = np.sqrt(np.mean(np.concatenate(res) ** 2))
    np.testing.assert_allclose(rms, container_fit.residual, rtol=1e-6)
    # finer output times for plotting
    run = container_fit.runs[2]
    fine = np.linspace(run.time[0], run.time[-1], 7)
    (_, _, coast, _) = container_fit.simulate([None, None, fine, None])
    assert coast.shape == (7,) and coast[0] == container_fit.initial_speeds[2]


def test_simulate_run_matches_the_reference(container):
    # function form against the independent reference, on noise-free data whose
    # rpm samples hit every corner (so linear joining is exact)
    t = np.arange(0.0, 601.0, 10.0)
    programme = ([0.0, 60.0, 300.0, 360.0], [0.0, 120.0, 120.0, 60.0])
    prop = container.propeller
    u, rpm = reference_speed(t, 3.0, container.curve, container.total_mass, programme,
                             lambda u, r: prop.net_thrust(u, rpm_to_rev_per_s(r)))
    run = TrialRun(t, u, shaft_speed=rpm_to_rev_per_s(rpm))
    sim = simulate_run(run, container.curve, container.total_mass, propeller=prop)
    np.testing.assert_allclose(sim, u, atol=1e-6, rtol=0)


# -- CSV records ------------------------------------------------------------------


def test_csv_round_trip_in_knots_and_kilonewtons(tmp_path, boat_fit):
    paths = []
    for i, run in enumerate(boat_fit.runs):
        paths.append(write_trial(run, tmp_path / f"run{i}.csv",
                                 units={"u": "knots", "thrust": "kN"}, comment="boat trial"))
    text = paths[0].read_text().splitlines()
    assert text[:2] == ["# boat trial", "t,u_knots,thrust_kN"]
    runs = read_trials(paths)
    for a, b in zip(runs, boat_fit.runs, strict=True):
        np.testing.assert_allclose(a.speed, b.speed, rtol=1e-15, atol=1e-15)
        np.testing.assert_allclose(a.thrust, b.thrust, rtol=1e-15)
        np.testing.assert_array_equal(a.time, b.time)
        assert a.name.endswith(".csv")
    fit = fit_trial(list(runs), u0="fit")
    for name, value in boat_fit.parameters.items():
        np.testing.assert_allclose(fit.parameters[name], value, rtol=1e-6, atol=1e-6,
                                   err_msg=name)


def test_csv_rpm_and_units_argument(tmp_path, container_runs):
    run = container_runs[0]
    path = write_trial(run, tmp_path / "acc.csv")
    assert path.read_text().splitlines()[0] == "t,u,rpm"
    back = read_trial(path)
    np.testing.assert_allclose(back.shaft_speed, run.shaft_speed, rtol=1e-15)
    # bare names with units declared by the caller
    path.write_text("t,u,thrust,heading\n0,0,1,90\n1,2,1,91\n2,4,1,92\n")
    r = read_trial(path, units={"u": "kn", "thrust": "kN"})
    np.testing.assert_allclose(r.speed, [0.0, 2 * 1852 / 3600, 4 * 1852 / 3600])
    np.testing.assert_allclose(r.thrust, 1000.0)


CSV_CASES = [
    # (id, file text, units, fragments of the message)
    ("missing-u", "t,speed,thrust\n0,0,1\n1,1,1\n2,2,1\n", None,
     ["missing column 'u'", "'speed'"]),
    ("missing-thrust", "t,u\n0,0\n1,1\n2,2\n", None, ["needs a 'thrust' column", "'rpm'"]),
    ("both", "t,u,thrust,rpm\n0,0,1,1\n1,1,1,1\n2,2,1,1\n", None, ["both thrust", "rpm"]),
    ("bad-unit", "t,u_furlongs,thrust\n0,0,1\n1,1,1\n2,2,1\n", None,
     ["column 'u_furlongs'", "unknown unit 'furlongs'", "u_knots"]),
    ("kn-for-force", "t,u,thrust_kn\n0,0,1\n1,1,1\n2,2,1\n", None,
     ["column 'thrust_kn'", "did you mean 'kN'"]),
    ("duplicate", "t,u,u_kn,thrust\n0,0,0,1\n1,1,1,1\n2,2,2,1\n", None,
     ["column 'u_kn'", "second 'u' column", "the first is 'u'"]),
    ("non-numeric", "t,u,thrust\n0,0,1\n1,fast,1\n2,2,1\n", None,
     ["column 'u'", "line 3", "'fast' is not a number"]),
    ("empty-cell", "t,u,thrust\n0,0,1\n1,,1\n2,2,1\n", None, ["column 'u'", "line 3", "empty"]),
    ("nan-cell", "t,u,thrust\n0,0,1\n1,1,nan\n2,2,1\n", None,
     ["column 'thrust'", "line 3", "'nan' is not a finite number"]),
    ("time-back", "# a comment\nt,u,thrust\n0,0,1\n2,1,1\n2,2,1\n3,3,1\n", None,
     ["column 't'", "line 5", "time 2.0 s does not increase on 2.0 s at line 4"]),
    ("few-rows", "t,u,thrust\n0,0,1\n1,1,1\n", None, ["2 data row(s)", "at least 3"]),
    ("ragged", "t,u,thrust\n0,0,1\n1,1\n2,2,1\n", None, ["line 3", "2 cells", "3 columns"]),
    ("units-comment", "# units: u=knots\nt,u,thrust\n0,0,1\n1,1,1\n2,2,1\n", None,
     ["line 1", "declares units in a comment", "'u_kn'"]),
    ("rpm-suffix", "t,u,rpm_min\n0,0,1\n1,1,1\n2,2,1\n", None,
     ["column 'rpm_min'", "takes no unit (name it rpm)"]),
    ("empty-file", "# nothing\n", None, ["no header line"]),
    ("units-key", "t,u,thrust\n0,0,1\n1,1,1\n2,2,1\n", {"speed": "knots"},
     ["unknown column 'speed'", "allowed"]),
]


@pytest.mark.parametrize("text, units, fragments", [c[1:] for c in CSV_CASES],
                         ids=[c[0] for c in CSV_CASES])
def test_csv_errors(tmp_path, text, units, fragments):
    path = tmp_path / "trial.csv"
    path.write_text(text)
    with pytest.raises(RecordError) as info:
        read_trial(path, units=units)
    message = str(info.value)
    assert isinstance(info.value, ConfigError)
    if "unknown column" not in message:  # a bad units= argument is not the file's fault
        assert str(path) in message, message
    for fragment in fragments:
        assert fragment in message, f"{fragment!r} not in {message!r}"


def test_csv_missing_file_and_bad_paths(tmp_path):
    with pytest.raises(RecordError, match="file not found"):
        read_trial(tmp_path / "nope.csv")
    with pytest.raises(RecordError, match="paths must be a list"):
        read_trials(str(tmp_path / "a.csv"))


# -- bad arguments ----------------------------------------------------------------

T = np.arange(20.0)  # [s]
U = np.linspace(0.0, 2.0, 20)  # [m/s]
F = np.full(20, 100.0)  # [N]
PROP = fs.container_ship_propeller()

BAD_CALLS = [
    ("time-not-increasing", lambda: fit_trial(np.r_[0.0, 1.0, 1.0, T[3:]], U, thrust=F),
     r"t must be strictly increasing, but t\[2\] = 1.0 s follows t\[1\] = 1.0 s"),
    ("time-multi", lambda: fit_trial([T, T[::-1]], [U, U], thrust=[F, F]),
     r"t\[1\] must be strictly increasing"),
    ("lengths", lambda: fit_trial(T, U[:-1], thrust=F), r"u has 19 samples but t has 20"),
    ("thrust-length", lambda: fit_trial(T, U, thrust=F[:5]), r"thrust has 5 samples but t has 20"),
    ("u-nan", lambda: fit_trial(T, np.r_[U[:4], np.nan, U[5:]], thrust=F),
     r"u\[4\] = nan; every sample must be a finite number"),
    ("thrust-inf", lambda: fit_trial(T, U, thrust=np.r_[F[:-1], np.inf]),
     r"thrust\[19\] = inf"),
    ("t-nan", lambda: fit_trial(np.r_[np.nan, T[1:]], U, thrust=F), r"t\[0\] = nan"),
    ("too-few", lambda: fit_trial(T[:12], U[:12], thrust=F[:12], u0=None),
     rf"too few samples to fit: 11 fitted speed sample\(s\) for 3 free parameter\(s\); "
     rf"need at least {3 + MIN_EXTRA_SAMPLES}"),
    ("run-too-short", lambda: fit_trial(T[:2], U[:2], thrust=F[:2]),
     r"t has 2 samples; a run needs at least 3"),
    ("both", lambda: fit_trial(T, U, thrust=F, shaft_speed=F, propeller=PROP),
     r"exactly one of thrust \[N\] and shaft_speed, got both"),
    ("neither", lambda: fit_trial(T, U), r"exactly one of thrust \[N\] and shaft_speed.*got none"),
    ("rpm-and-shaft-speed", lambda: fit_trial(T, U, rpm=F, shaft_speed=F, propeller=PROP),
     r"shaft_speed \[rev/s\] or the deprecated rpm \[rev/min\], not both"),
    ("shaft-speed-no-propeller", lambda: fit_trial(T, U, shaft_speed=np.full(20, 1.0)),
     r"needs propeller=Propeller"),
    ("propeller-type", lambda: fit_trial(T, U, shaft_speed=np.full(20, 1.0), propeller="MSS"),
     r"propeller must be a Propeller, got 'MSS'"),
    ("rpm-as-rev-per-s", lambda: fit_trial(T, U, shaft_speed=np.full(20, 60.0), propeller=PROP),
     r"shaft speed \[0\] = 60.0 rev/s \(3600.0 rpm\) exceeds max_shaft_speed.*not rpm"),
    ("law", lambda: fit_trial(T, U, thrust=F, law="quadratc"),
     r"unknown law 'quadratc' \(did you mean 'quadratic'\?\); allowed: 'power', 'quadratic'"),
    ("degree-missing", lambda: fit_trial(T, U, thrust=F, law="polynomial"),
     r"law='polynomial' needs degree, an integer >= 1.*got degree=None"),
    ("degree-unused", lambda: fit_trial(T, U, thrust=F, degree=3),
     r"degree is only for law='polynomial', got degree=3 with law='power'"),
    ("mass", lambda: fit_trial(T, U, thrust=F, mass=-1.0),
     r"mass must be finite and > 0, got -1.0"),
    ("u0-word", lambda: fit_trial(T, U, thrust=F, u0="first"),
     r"u0 must be None \(first samples\), 'fit' or speeds \[m/s\], got 'first'"),
    ("u0-count", lambda: fit_trial([T, T], [U, U], thrust=[F, F], u0=[0.0, 1.0, 2.0]),
     r"u0 must hold one initial speed per run \(2\), got 3"),
    ("runs-count", lambda: fit_trial([T, T], [U, U, U], thrust=[F, F]),
     r"u must hold one array \(or number\) per run: t has 2 runs, u has 3"),
    ("u-missing", lambda: fit_trial(T, thrust=F), r"u \[m/s\] is required"),
    ("records-and-arrays", lambda: fit_trial([TrialRun(T, U, thrust=F)], U),
     r"'u' must not be given with TrialRun records"),
    ("run-both", lambda: TrialRun(T, U, thrust=F, shaft_speed=F, name="a"),
     r"run 'a': give exactly one of thrust \[N\] and shaft_speed \[rev/s\], got both"),
    ("confidence", lambda: fit_trial(T, U, thrust=F, confidence=95),
     r"confidence must be a number in \(0, 1\), such as 0.95, got 95"),
    ("zero-speeds", lambda: fit_trial(T, np.zeros(20), thrust=F),
     r"every speed sample is 0 m/s"),
]


@pytest.mark.parametrize("call, match", [c[1:] for c in BAD_CALLS], ids=[c[0] for c in BAD_CALLS])
def test_bad_arguments(call, match):
    with pytest.raises(ParameterError, match=match):
        call()


def test_data_no_ship_could_give_end_instead_of_hanging(monkeypatch):
    # a hostile review: a speed falling below 0 under +1 MN made least_squares try
    # parameters whose ODE is stiff, and the explicit solver ran for over ten minutes;
    # each run's simulation now has a budget of right-hand sides (cut here, to be quick)
    import fuzzyship.fit as fit_module

    monkeypatch.setattr(fit_module, "_FIT_CALLS", 2_000)
    monkeypatch.setattr(fit_module, "_FIT_CALLS_PER_SAMPLE", 0)
    t = np.linspace(0.0, 1000.0, 101)
    fit = fit_trial(t, -np.linspace(0.0, 5.0, 101), thrust=1e6)
    assert not fit.success
    assert "do not identify" in fit.message and "too stiff to follow" in fit.message


def test_callback_is_called_once_per_iteration():
    # a new user's review: a long fit showed nothing; the CLI's --progress counts these
    import fuzzyship.fit as fit_module

    t = np.linspace(0.0, 60.0, 61)
    run = TrialRun(t, np.zeros_like(t), thrust=np.full_like(t, 500.0))
    u = simulate_run(run, fs.PowerLaw(50.0, 2.0), 1000.0, u0=0.5)
    calls = []
    fit = fit_trial(t, u, thrust=np.full_like(t, 500.0), callback=lambda: calls.append(1))
    assert fit.success and 1 <= len(calls) <= fit_module.MAX_NFEV
    with pytest.raises(ParameterError, match="callback must be callable"):
        fit_trial(t, u, thrust=np.full_like(t, 500.0), callback=3)


def test_the_budget_grows_with_the_samples(monkeypatch):
    # a maintainer's review: a fixed budget of 40,000 right-hand sides failed a true
    # ship's 10 min log at 1 Hz, whose noisy thrust puts a kink at every sample; the
    # budget is 400 per sample on top of the base (the base is cut to 0 here)
    import fuzzyship.fit as fit_module

    monkeypatch.setattr(fit_module, "_FIT_CALLS", 0)
    rng = np.random.default_rng(0)
    t = np.arange(61.0)
    thrust = 8e5 + 2e5 * rng.standard_normal(t.size)
    mass, curve = 2.24e7, fs.PowerLaw(6632.8, 2.0)
    sol = integrate.solve_ivp(lambda tt, y: [(np.interp(tt, t, thrust) - curve(y[0])) / mass],
                              (0.0, t[-1]), [5.0], t_eval=t, rtol=1e-10, atol=1e-10,
                              max_step=1.0)
    fit = fit_trial(t, sol.y[0], thrust=thrust, mass=mass)
    assert fit.success and "too stiff" not in fit.message
    assert fit.curve.exponent == pytest.approx(2.0, abs=0.02)
    monkeypatch.setattr(fit_module, "_FIT_CALLS_PER_SAMPLE", 10)  # a budget too small
    assert "too stiff to follow" in fit_trial(t, sol.y[0], thrust=thrust, mass=mass).message


def test_data_that_determine_nothing_are_not_a_success():
    # the previous session's note: random speeds against random thrusts converged
    # (xtol) with the mass at 114 % and R at 301-862 % standard error, and the fit
    # said success; the CLI would then have written them into the config
    import fuzzyship.fit as fit_module

    rng = np.random.default_rng(1)
    t = np.linspace(0.0, 600.0, 30)
    fit = fit_trial(t, rng.uniform(0.0, 10.0, t.size), thrust=rng.uniform(0.0, 1e6, t.size))
    assert np.isfinite(fit.standard_errors["mass"])  # full rank: the new check decides
    assert fit.standard_errors["mass"] > fit_module.MAX_RELATIVE_ERROR * fit.mass
    assert not fit.success
    assert "the data do not determine the mass (" in fit.message
    assert "standard errors above 50%" in fit.message
    with pytest.raises(ParameterError, match=r"the fit did not succeed \(.*\), so its "
                       "intervals bound nothing"):
        fit.uncertainty()


def test_a_column_with_a_unit_keeps_it_whatever_units_says(tmp_path):
    # units= is for bare names: fuzzyship fit passes its config's units for them, and a
    # run that names its own (u_kn) was refused as declared twice
    from fuzzyship.records import read_trial

    path = tmp_path / "run.csv"
    path.write_text("t,u_kn,thrust\n0,0,1\n1,1,1\n2,2,1\n")
    run = read_trial(path, units={"u": "m/s", "thrust": "kN"})
    assert run.speed[1] == pytest.approx(1852.0 / 3600.0)  # knots, from its name
    assert run.thrust[1] == 1000.0  # the bare name, in units='s kN


def test_an_exponent_on_its_bound_is_not_a_success():
    # a units review: a mass 7.5 times too light drove the exponent to 6 with a residual
    # of 1.3 m/s against 0.02 m/s of noise, and the fit said success
    fit = fit_trial(boat_runs(), mass=8.0 * BOAT_MASS, u0="fit")  # far too heavy: 0.5
    assert fit.parameters["exponent"] == pytest.approx(0.5)
    assert not fit.success
    assert "no hull's exponent is 0.5 or 6: the power law cannot follow these data" \
        in fit.message
    assert fit_trial(boat_runs(), mass=BOAT_MASS, u0="fit").success  # the right mass


@pytest.mark.parametrize("header, hint", [
    ("time,speed_kn,thrust_kN", "(is 'time' the time? name it t if it is in s, else "
                                "t_<unit>: 't_ms', 't_min' or 't_h')"),
    ("time_ms,u,thrust", "(is 'time_ms' the time? name it t_ms)"),
    ("t,speed_kn,thrust_kN", "(is 'speed_kn' the surge speed through the water? name it "
                             "u_kn)"),
    ("t,STW,thrust", "(is 'STW' the surge speed through the water? name it u if it is in "
                     "m/s, else u_<unit>: 'u_knots', 'u_kn', 'u_knot', 'u_kt', 'u_kts', "
                     "'u_km/h' or 'u_mph')"),
])
def test_a_log_s_own_names_for_time_and_speed_get_a_hint(tmp_path, header, hint):
    # a units review: 'time,speed_kn,thrust_kN' got "missing column 't'", then 'u',
    # with no word that speed_kn looks like the speed
    from fuzzyship.records import RecordError, read_trial

    path = tmp_path / "log.csv"
    path.write_text(header + "\n0,0,1\n1,1,1\n2,2,1\n")
    with pytest.raises(RecordError) as error:
        read_trial(path)
    assert str(error.value).endswith(hint)


@pytest.mark.parametrize("factor", [0.5, 2.0])
def test_a_wrong_given_mass_is_not_a_success(factor):
    # a hostile review: a mass given twice too large fitted an exponent inside its
    # bounds with a residual 18 times the noise, and the fit said success
    import fuzzyship.fit as fit_module

    runs = boat_runs()
    noise = fit_module.sample_noise(runs)
    assert noise == pytest.approx(NOISE, rel=0.25)  # what the samples show
    fit = fit_trial(runs, mass=factor * BOAT_MASS, u0="fit")
    assert fit.residual > fit_module.MAX_NOISE_RATIO * noise
    assert not fit.success
    assert "times the noise the samples show" in fit.message
    assert "the model does not follow these data (check a given mass" in fit.message


def test_samples_at_rest_do_not_make_a_good_fit_fail():
    # a hostile review: a log started 20 minutes before the engine put the 10th
    # percentile of the speeds at noise about 0, where R (a fraction of a newton) is
    # not determined, and a good fit was refused
    specs = [("rest, then 800 N", 0.0, ([0.0, 30.0, 32.0], [0.0, 0.0, 800.0]), 70.0)]
    fit = fit_trial(boat_runs(specs=specs), law="polynomial", degree=2, u0="fit")
    assert fit.success, fit.message
    assert "do not determine" not in fit.message


def test_noise_free_runs_that_settle_are_a_success(monkeypatch):
    # a maintainer's review: their second differences showed only rounding (1e-13 m/s),
    # and the fit's own integration error was 488,448 times that
    import test_fit as this

    monkeypatch.setattr(this, "NOISE", 0.0)
    specs = [("a", 0.0, ([0.0, 2.0], [0.0, 800.0]), 400.0),
             ("b", 1.0, ([0.0, 2.0], [0.0, 300.0]), 400.0)]
    fit = fit_trial(boat_runs(specs=specs), u0="fit")
    assert fit.success, fit.message
    assert fit.residual < 1e-6


def test_a_coefficient_in_other_units_carries_the_exponents_share():
    # a maintainer's review: the CLI's table and the YAML's rounding used different
    # errors for a power law's coefficient in knots; both now come from here
    from fuzzyship.fit import parameter_in_units

    fit = fit_trial(boat_runs(), u0="fit")
    knot = 1852.0 / 3600.0
    value, error = parameter_in_units(fit, "coefficient", knot, 1000.0)
    assert value == pytest.approx(fit.parameters["coefficient"]
                                  * knot ** fit.parameters["exponent"] / 1000.0)
    # by sampling the covariance: the error of c s^l / f with c and l correlated
    names = list(fit.parameter_names)
    i, j = names.index("coefficient"), names.index("exponent")
    cov = np.asarray(fit.covariance)[np.ix_([i, j], [i, j])]
    draws = np.random.default_rng(0).multivariate_normal(
        [fit.parameters["coefficient"], fit.parameters["exponent"]], cov, 200_000)
    sampled = np.std(draws[:, 0] * knot ** draws[:, 1] / 1000.0)
    assert error == pytest.approx(sampled, rel=0.02)
    assert parameter_in_units(fit, "mass", mass=1000.0) == pytest.approx(
        (fit.mass / 1000.0, fit.standard_errors["mass"] / 1000.0))


def test_correlated_noise_fails_unless_the_log_s_noise_is_given(monkeypatch):
    # a hostile review: 8 s waves of 0.05 m/s on the speed (correlated, which second
    # differences do not see) left 6 times the estimated noise, and there was no way to
    # say what the log's noise is. Here over a white noise of 0.002 m/s.
    import test_fit as this

    monkeypatch.setattr(this, "NOISE", 0.002)
    runs = []
    for r in boat_runs():
        waves = 0.05 * np.sin(2.0 * np.pi * r.time / 8.0 + len(runs))
        runs.append(TrialRun(r.time, r.speed + waves, thrust=r.thrust, name=r.name))
    estimated = fit_trial(runs, u0="fit")
    assert not estimated.success
    assert estimated.misfit and "then give the log's noise, its standard deviation about " \
        "the true speed (the RMS residual, 0.035 m/s, is that if the model is right)" in \
        estimated.message
    # the waves' and the white noise's standard deviation together
    given = fit_trial(runs, u0="fit", noise=math.hypot(0.05 / math.sqrt(2.0), this.NOISE))
    assert given.success, given.message
    # and it says that its acceptance rests on the noise given (a hostile review: a
    # success with a given noise did not say so)
    assert given.noise_given and given.noise == math.hypot(0.05 / math.sqrt(2.0), this.NOISE)
    assert "is accepted against the noise given (0.035 m/s)" in given.message
    assert "times the noise the samples show" in given.message
    assert not estimated.noise_given and estimated.noise < 0.01
    assert_recovers(given, BOAT.coefficient, BOAT.exponent, BOAT_MASS, cover=False)
    # a noise given too small still shows a model that does not follow the data
    tight = fit_trial(runs, u0="fit", noise=this.NOISE)
    assert not tight.success
    assert "times the noise given (0.002 m/s; at most 5 is accepted)" in tight.message
    assert "or the noise given is too small" not in tight.message  # the samples agree
    # white noise of 0.002 m/s, said to be 0.0002: the samples show the noise given is
    # what is wrong (a hostile review: the verdict blamed the model only)
    white = fit_trial(boat_runs(), u0="fit", noise=0.1 * this.NOISE)
    assert not white.success
    assert "or the noise given is too small: the residual is 0.8" in white.message
    with pytest.raises(ParameterError, match="noise must be"):
        fit_trial(runs, noise=-0.1)
    # a noise as large as the speeds' changes would accept any model (a hostile review:
    # 100 m/s passed a 0.4 m/s misfit)
    with pytest.raises(ParameterError, match=r"noise = 100.0 m/s is not below half the "
                                             r"span of the recorded speeds"):
        fit_trial(runs, noise=100.0)


def ar1_runs(seed, correlation, sd, white=0.0):
    """The boat's runs with AR(1) speed noise of standard deviation ``sd`` [m/s] and
    lag-1 ``correlation`` per sample (waves, a filtered log), plus white noise of
    ``white`` [m/s], over the runs' own white 1e-4 m/s."""
    rng = np.random.default_rng(100 + seed)
    runs = []
    for r in boat_runs(seed=seed):
        e = np.empty(r.time.size)
        e[0] = rng.normal(0.0, sd)
        kick = rng.normal(0.0, sd * math.sqrt(1.0 - correlation**2), r.time.size)
        for i in range(1, e.size):
            e[i] = correlation * e[i - 1] + kick[i]
        e += rng.normal(0.0, white, e.size) if white else 0.0
        runs.append(TrialRun(r.time, r.speed + e, thrust=r.thrust, name=r.name))
    return runs


TRUTH = {"coefficient": BOAT.coefficient, "exponent": BOAT.exponent, "mass": BOAT_MASS}


def coverage_and_calibration(fits):
    """Misses of the truth by each 95 % interval, and each parameter's spread over the
    fits against its median standard error (1 when the errors are right)."""
    misses = {name: sum(not f.confidence_intervals[name][0] <= value
                        <= f.confidence_intervals[name][1] for f in fits)
              for name, value in TRUTH.items()}
    spread = {name: float(np.std([f.parameters[name] for f in fits])
                          / np.median([f.standard_errors[name] for f in fits]))
              for name in TRUTH}
    return misses, spread


def test_correlated_noise_widens_the_intervals_until_they_cover(boat_fit, monkeypatch):
    # a new user's review: AR(1) waves (coefficient 0.97 per sample) put the truth outside
    # the 95 % intervals; measured, 17 of 20 fits missed the coefficient before the
    # intervals took the residuals' correlation into account
    import test_fit as this

    monkeypatch.setattr(this, "NOISE", 1e-4)
    fits = [fit_trial(ar1_runs(seed, 0.97, 0.02), u0="fit", noise=0.02) for seed in range(12)]
    misses, spread = coverage_and_calibration(fits)
    # at 95 %, 4 misses in 12 has a chance of 2e-3; the uncorrected intervals missed 10
    assert max(misses.values()) <= 3, misses
    # and not by being far too wide: the errors match the estimates' own spread
    for name in ("coefficient", "exponent"):
        assert 0.6 < spread[name] < 1.6, spread
    for fit in fits:
        n = sum(r.time.size for r in fit.runs)
        assert 1.0 <= n / fit.effective_samples <= n
        assert 0.8 < fit.noise_correlation < 0.99, fit.noise_correlation
        assert "the residuals are correlated (lag-1 autocorrelation" in fit.message
    # sampled every 0.2 s for 4 s, then every 1 s: a correlation per sample is not one
    # per second, and the message says so (a referee measured coverage of 63-87 % there)
    uneven = []
    for r in ar1_runs(0, 0.97, 0.02):
        keep = (r.time <= 4.0) | (np.round(r.time / 0.2) % 5 == 0)
        uneven.append(TrialRun(r.time[keep], r.speed[keep], thrust=r.thrust[keep],
                               name=r.name))
    mixed = fit_trial(uneven, u0="fit", noise=0.02)
    assert "counted per sample, while the sampling interval of 'accelerate 800 N'" in \
        mixed.message
    assert "counted per sample" not in fits[0].message
    # white noise of 0.02 m/s (the fixture's, made before NOISE was patched): the
    # intervals of independent noise, within a few percent
    n = sum(r.time.size for r in boat_fit.runs)
    assert np.std(boat_fit.runs[0].speed - boat_runs(seed=BOAT_SEED)[0].speed) > 0.015
    assert boat_fit.noise_order == 0 and boat_fit.effective_samples >= 0.9 * n
    assert "correlated" not in boat_fit.message


@pytest.mark.xfail(strict=True, reason="white noise over a slow AR(1) part hides the slow "
                   "part from the residuals' correlation: the intervals stay too narrow "
                   "(docs/fit.md, 'Correlated noise')")
def test_white_noise_over_a_slow_correlated_part_is_covered(monkeypatch):
    import test_fit as this

    monkeypatch.setattr(this, "NOISE", 1e-4)
    fits = [fit_trial(ar1_runs(seed, 0.97, 0.01, white=0.02), u0="fit", noise=0.022)
            for seed in range(6)]
    misses, _ = coverage_and_calibration(fits)
    # 2 misses in 6 at 95 % has a chance of 3 %; today's intervals miss 3
    assert max(misses.values()) <= 1, misses


def test_a_propeller_of_its_own_is_refused_not_fitted_as_the_plain_one(container, container_runs):
    # a maintainer's review: the fit's simulation computed a derated subclass's thrust
    # as the plain propeller's, while its starting point used the subclass's own
    import dataclasses

    @dataclasses.dataclass(frozen=True)
    class Derated(fs.Propeller):
        def net_thrust(self, u, n):
            return 0.6 * super().net_thrust(u, n)

    derated = Derated(**dataclasses.asdict(container.propeller))
    with pytest.raises(ParameterError, match="propeller is a Derated with a thrust of its own"):
        fit_trial(container_runs, propeller=derated)
    with pytest.raises(ParameterError, match="records shaft speed, so the fit computes"):
        simulate_run(container_runs[0], fs.PowerLaw(6632.8, 2.0), 2.2e7, propeller=derated)


def test_the_fit_s_region_as_an_uncertainty_bounds_the_true_ship():
    # a naval architect's review: a model on the fitted curve and mass bounds that
    # curve, not the ship; the true speed lay above the upper bound at 13 % of the times.
    # TrialFit.uncertainty carries the fit's region into the model's family
    t = np.linspace(0.0, 40.0, 201)
    exact = integrate.solve_ivp(lambda tt, y: [(600.0 - BOAT(y[0])) / BOAT_MASS], (0.0, 40.0),
                                [0.5], t_eval=t, method="DOP853", rtol=1e-11, atol=1e-12).y[0]
    plain_misses = 0
    for seed in (1, 2, 5, 6):
        fit = fit_trial(boat_runs(seed=seed), u0="fit")
        assert fit.speed_span[0] < 0.5 and fit.speed_span[1] > 4.5  # the runs' speeds
        family = fit.uncertainty()
        low, high = family.resistance_factor
        assert 0.97 < low < 1.0 < high < 1.03, (low, high)  # a fit of 0.2 % errors
        assert family.mass[0] < fit.mass < family.mass[1]
        model = fs.SurgeModel(mass=fit.mass, curve=fit.curve, speed_range=(0.0, 6.0),
                              tolerance=0.05, regimes=[fs.Regime(
                                  "all", fs.Membership("trapmf", [0.0, 0.0, 6.0, 6.0]))])
        plain = model.simulate(600.0, t, 0.5)
        plain_misses += bool(np.any((exact < plain.lower) | (exact > plain.upper)))
        wide = model.simulate(600.0, t, 0.5, uncertainty=family)
        assert wide.ok and np.all(wide.lower <= exact) and np.all(exact <= wide.upper), seed
        # a higher level widens the region (Scheffé's q grows)
        wider = fit.uncertainty(confidence=0.999).resistance_factor
        assert wider[0] < low and wider[1] > high
    assert plain_misses >= 2  # measured: 3 of these 4 seeds
    # the speeds where the factor must hold, and what is refused
    fit = fit_trial(boat_runs(), u0="fit")
    near_rest = fit.uncertainty(speeds=[0.01, 4.0]).resistance_factor
    assert near_rest[1] > fit.uncertainty().resistance_factor[1]  # ln u: the exponent's share
    for bad, match in (({"speeds": [0.0, 1.0]}, "speeds must be finite speeds > 0"),
                       ({"speeds": []}, "speeds must be finite speeds > 0"),
                       ({"confidence": 1.0}, r"confidence must be a number in \(0, 1\)")):
        with pytest.raises(ParameterError, match=match):
            fit.uncertainty(**bad)


def test_csv_times_in_other_units_and_units_in_brackets(tmp_path):
    # loggers write milliseconds and spreadsheets label 'u [kn]' (a naval architect's
    # review: both were refused, the brackets with no hint that they were the unit)
    path = tmp_path / "trial.csv"
    path.write_text("t_ms,u [kn],thrust (kN),heading [deg]\n0,0,1,90\n500,2,1,91\n"
                    "1000,4,1.5,92\n")
    run = read_trial(path)
    np.testing.assert_allclose(run.time, [0.0, 0.5, 1.0])
    np.testing.assert_allclose(run.speed, [0.0, 2 * 1852 / 3600, 4 * 1852 / 3600])
    np.testing.assert_allclose(run.thrust, [1000.0, 1000.0, 1500.0])
    minutes = tmp_path / "minutes.csv"
    write_trial(run, minutes, units={"t": "min", "u": "kn"})
    assert minutes.read_text().splitlines()[0] == "t_min,u_kn,thrust"
    np.testing.assert_allclose(read_trial(minutes).time, run.time, rtol=1e-15)
    path.write_text("t [s],u [furlongs],thrust\n0,0,1\n1,1,1\n2,2,1\n")
    with pytest.raises(RecordError, match=r"column 'u \[furlongs\]'.*unknown unit "
                                          r"'furlongs'"):
        read_trial(path)


def test_csv_reports_every_bad_cell_of_a_file_at_once(tmp_path):
    path = tmp_path / "trial.csv"
    path.write_text("t,u,thrust\n0,0,1\n1,fast,1\n2,2,\n1.5,3,1\n4,4,1\n")
    with pytest.raises(RecordError) as info:
        read_trial(path)
    error = info.value
    assert [(e.column, e.line) for e in error.problems] == [("u", 3), ("thrust", 4), ("t", 5)]
    lines = str(error).splitlines()
    assert lines[0] == f"file {str(path)!r}: 3 problems:"
    assert "'fast' is not a number" in lines[1] and "empty" in lines[2]
    assert "time 1.5 s does not increase on 2.0 s at line 4" in lines[3]
    assert error.file == str(path)


def test_read_trials_reports_every_bad_file_at_once(tmp_path):
    good, bad, worse = (tmp_path / n for n in ("good.csv", "bad.csv", "worse.csv"))
    good.write_text("t,u,thrust\n0,0,1\n1,1,1\n2,2,1\n")
    bad.write_text("t,speed,thrust\n0,0,1\n1,1,1\n2,2,1\n")
    worse.write_text("t,u,thrust\n0,0,1\n1,x,1\n2,2,1\n3,y,1\n")
    with pytest.raises(RecordError) as info:
        read_trials([bad, good, worse])
    error = info.value
    assert [e.file for e in error.problems] == [str(bad), str(worse), str(worse)]
    assert str(error).startswith("3 problems in 2 files:\n") and error.file is None
    assert "missing column 'u'" in str(error) and "'y' is not a number" in str(error)
    assert len(read_trials([good, good])) == 2


def test_times_in_milliseconds_warn():
    # a naval architect's review: a run's times in ms fitted without a word, the mass a
    # thousand times the ship's (the CLI caught it against the config's mass)
    from fuzzyship.errors import UnitsWarning
    from fuzzyship.fit import COARSE_SAMPLING, LONG_RUN

    runs = boat_runs()
    for run in runs:  # as recorded (0.2 s apart, at most a minute): no question
        assert run.time[-1] < LONG_RUN
    run = runs[0]
    with pytest.warns(UnitsWarning, match=r"run 'accelerate 800 N': time spans 4e\+04 s "
                      r"\(11.1 h\) with a sample every 200 s .*milliseconds"):
        TrialRun(run.time * 1000, run.speed, thrust=run.thrust, name=run.name)
    hours = np.arange(0.0, 2 * LONG_RUN, 1.0)  # a long log sampled every second: fine
    TrialRun(hours, np.ones_like(hours), thrust=1.0)
    coarse = np.arange(0.0, LONG_RUN, 2 * COARSE_SAMPLING)  # coarse but short: fine
    TrialRun(coarse, np.ones_like(coarse), thrust=1.0)
