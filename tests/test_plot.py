"""Tests of fuzzyship.plot: every function draws what it says, on the axes it is given,
and returns its artists; result objects plot through lazy ``.plot()`` methods; no
computation module imports matplotlib."""

from __future__ import annotations

import ast
import importlib.util
import subprocess
import sys
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # before pyplot: tests never open a window

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402

from fuzzyship import paper, plot  # noqa: E402
from fuzzyship.curves import PowerLaw  # noqa: E402
from fuzzyship.errors import DomainWarning, ParameterError  # noqa: E402
from fuzzyship.membership import Membership  # noqa: E402
from fuzzyship.model import SurgeModel  # noqa: E402
from fuzzyship.partition import partition  # noqa: E402
from fuzzyship.tune import FreeParameters, tune  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "fuzzyship"


@pytest.fixture(autouse=True)
def _close_pyplot():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def two_regimes():
    """A small two-regime ship: R = 10 u^2 on [0, 5] m/s."""
    return SurgeModel(
        mass=1000.0, curve=PowerLaw(10.0, 2.0), speed_range=(0.0, 5.0), tolerance=0.1,
        regimes={"slow": Membership("trapmf", (0.0, 0.0, 2.0, 3.0)),
                 "fast": Membership("trapmf", (2.0, 3.0, 5.0, 5.0))},
        name="test ship",
    )


@pytest.fixture(scope="module")
def crossing_run(two_regimes):
    """From rest to 4 m/s: the dominant regime changes from 'slow' to 'fast'."""
    m = two_regimes
    t = np.linspace(0.0, 300.0, 301)
    return m.simulate(float(m.thrust_for_speed(4.0)), t, u0=0.0, reference=True)


@pytest.fixture(scope="module")
def report(two_regimes):
    free = [FreeParameters("slow", (3,), ((2.5, 4.0),)),
            FreeParameters("fast", (0,), ((1.0, 2.5),))]
    return tune(two_regimes, "resistance", free=free, maxiter=1)[1]


def _ax():
    return plot.new_figure()[1]


# -- memberships ---------------------------------------------------------------------


def test_memberships_draw_one_line_per_regime_and_every_rule_interval(two_regimes):
    m, ax = two_regimes, _ax()
    art = plot.plot_memberships(m, ax=ax)
    assert set(art) == {"memberships", "intervals"}
    assert len(art["memberships"]) == len(ax.lines) == len(m.regimes)
    assert len(art["intervals"]) == len(ax.collections) == len(m.regimes)
    assert all(isinstance(c, LineCollection) for c in art["intervals"])
    assert sum(len(c.get_segments()) for c in art["intervals"]) == len(m.rules)
    for i, (line, regime) in enumerate(zip(art["memberships"], m.regimes, strict=True)):
        u = line.get_xdata()
        np.testing.assert_allclose(line.get_ydata(), regime.membership(u), atol=1e-15)
        assert line.get_label() == regime.name
        assert to_rgba(line.get_color()) == to_rgba(plot.regime_color(i))
    # each bracket spans its rule's interval
    ends = sorted((seg[0, 0], seg[-1, 0]) for c in art["intervals"] for seg in c.get_segments())
    np.testing.assert_allclose(ends, sorted(r.interval for r in m.rules))
    assert ax.get_xlim() == pytest.approx(m.speed_range)
    assert ax.get_xlabel() == "speed u [m/s]" and "[-]" in ax.get_ylabel()


def test_memberships_hats_and_no_rules(two_regimes):
    m, ax = two_regimes, _ax()
    art = plot.plot_memberships(m, ax=ax, rules=False, hats=True)
    assert "intervals" not in art
    assert len(art["hats"]) == len(ax.collections) == len(m.regimes)
    assert sum(len(c.get_segments()) for c in art["hats"]) == len(m.rules)
    rule = m.rules[1]
    seg = art["hats"][0].get_segments()[1]
    np.testing.assert_allclose(seg[:, 1], rule.weight(seg[:, 0]))


def test_memberships_on_pyplot_current_axes(two_regimes):
    plt.figure()
    ax = plt.gca()
    art = plot.plot_memberships(two_regimes)
    assert art["memberships"][0].axes is ax


def test_plot_functions_refuse_what_is_not_axes(two_regimes):
    with pytest.raises(ParameterError, match="ax must be a matplotlib Axes or None, got 3"):
        plot.plot_memberships(two_regimes, ax=3)


# -- resistance ----------------------------------------------------------------------


@pytest.mark.parametrize("deviation", [False, True])
def test_resistance_curve_nominal_and_band(two_regimes, deviation):
    m, ax = two_regimes, _ax()
    art = plot.plot_resistance(m, ax=ax, deviation=deviation)
    assert set(art) == {"band", "curve", "nominal"}
    assert isinstance(art["band"], PolyCollection)
    assert len(ax.lines) == 2 and len(ax.collections) == 1
    u = art["curve"].get_xdata()
    base = m.curve(u) if deviation else 0.0
    np.testing.assert_allclose(art["curve"].get_ydata(), m.curve(u) - base, atol=1e-9)
    np.testing.assert_allclose(art["nominal"].get_ydata(), m.resistance(u) - base, atol=1e-9)
    # the shaded band contains the curve: its polygon spans [R_lo, R_hi]
    r_lo, r_hi = m.resistance_bounds(u)
    verts = art["band"].get_paths()[0].vertices
    assert verts[:, 1].min() == pytest.approx(np.min(r_lo - base))
    assert verts[:, 1].max() == pytest.approx(np.max(r_hi - base))
    assert "[N]" in ax.get_ylabel()


# -- simulations ---------------------------------------------------------------------


def test_simulation_scalar_run(crossing_run):
    res, ax = crossing_run, _ax()
    art = plot.plot_simulation(res, ax=ax)
    assert {"band", "lower", "upper", "nominal", "reference", "regimes", "limits"} <= set(art)
    assert "exits" not in art and art["limits"] == []
    assert len(ax.lines) == 4  # lower, upper, nominal, reference
    assert len(ax.collections) == 1 and isinstance(art["band"], PolyCollection)
    np.testing.assert_array_equal(art["nominal"].get_ydata(), res.nominal)
    np.testing.assert_array_equal(art["reference"].get_ydata(), res.reference)
    # slow first, then fast, each shaded in its membership colour
    assert len(art["regimes"]) == 2
    labels = [p.get_label() for p in art["regimes"]]
    assert labels == ["regime: slow", "regime: fast"]
    for i, patch in enumerate(art["regimes"]):
        assert to_rgba(patch.get_facecolor())[:3] == to_rgba(plot.regime_color(i))[:3]
    x0 = art["regimes"][1].get_extents().x0  # the switch lies where nominal passes 2.5 m/s
    t_switch = ax.transData.inverted().transform((x0, 0))[0]
    k = np.searchsorted(res.t, t_switch - 1e-9)
    assert res.nominal[k - 1] < 2.5 <= res.nominal[k] + 1e-9
    assert ax.get_xlabel() == "time t [s]" and ax.get_ylabel() == "speed u [m/s]"


def test_simulation_without_shading_or_reference(two_regimes):
    m = two_regimes
    res = m.simulate(float(m.thrust_for_speed(1.0)), np.linspace(0, 50, 51), u0=1.0)
    ax = _ax()
    art = plot.plot_simulation(res, ax=ax, shade_regimes=False)
    assert "reference" not in art and art["regimes"] == [] and not ax.patches
    assert len(ax.lines) == 3


def test_simulation_deviation_is_relative_to_the_exact_speed(crossing_run):
    art = plot.plot_simulation(crossing_run, ax=_ax(), deviation=True)
    np.testing.assert_array_equal(art["reference"].get_ydata(), 0.0)
    lower = art["lower"].get_ydata()
    upper = art["upper"].get_ydata()
    assert np.all(lower <= 0) and np.all(upper >= 0)  # the enclosure, seen as deviations
    assert "minus exact" in art["nominal"].axes.get_ylabel()


def test_simulation_batch_picks_a_scenario(two_regimes):
    m = two_regimes
    t = np.linspace(0.0, 100.0, 101)
    res = m.simulate(float(m.thrust_for_speed(3.0)), t, u0=np.array([0.5, 4.5]))
    assert res.nominal.ndim == 2
    art0 = plot.plot_simulation(res, ax=_ax())
    np.testing.assert_array_equal(art0["nominal"].get_ydata(), res.nominal[0])
    art1 = plot.plot_simulation(res, ax=_ax(), scenario=1)
    np.testing.assert_array_equal(art1["nominal"].get_ydata(), res.nominal[1])
    np.testing.assert_array_equal(art1["upper"].get_ydata(), res.upper[1])
    with pytest.raises(ParameterError, match=r"scenario must be an integer in 0..1 for this "
                                             r"batch of 2 runs, got 2"):
        plot.plot_simulation(res, ax=_ax(), scenario=2)
    with pytest.raises(ParameterError, match="got True"):
        plot.plot_simulation(res, ax=_ax(), scenario=True)


def test_simulation_scalar_run_has_only_scenario_zero(crossing_run):
    plot.plot_simulation(crossing_run, ax=_ax(), scenario=0)
    with pytest.raises(ParameterError, match="scenario 1 does not exist: the result is a "
                                             "scalar run"):
        plot.plot_simulation(crossing_run, ax=_ax(), scenario=1)


@pytest.mark.parametrize("outputs", ["summary", "final"])
@pytest.mark.parametrize("u0", [0.5, [0.5, 4.5]])
def test_simulation_without_trajectories_says_what_to_run(two_regimes, outputs, u0):
    res = two_regimes.simulate(float(two_regimes.thrust_for_speed(3.0)),
                               np.linspace(0.0, 10.0, 11), u0, outputs=outputs)
    figures = plt.get_fignums()
    for draw in (res.plot, lambda: plot.plot_simulation(res)):
        with pytest.raises(ParameterError, match=r"plot_simulation needs the trajectories: "
                           rf"run simulate\(..., outputs='all'\), not outputs='{outputs}'"):
            draw()
    assert plt.get_fignums() == figures  # refused before a figure was made


def test_simulation_marks_domain_exits(two_regimes):
    m = two_regimes
    t = np.linspace(0.0, 400.0, 401)
    with pytest.warns(DomainWarning):  # pushed past the top of the range
        res = m.simulate(float(m.thrust_for_speed(5.0)) * 1.5, t, u0=4.0)
    assert res.exits
    ax = _ax()
    art = plot.plot_simulation(res, ax=ax)
    times, speeds = art["exits"].get_data()
    assert len(times) == len(res.exits)
    np.testing.assert_allclose(times, [e.time for e in res.exits])
    np.testing.assert_allclose(speeds, [e.speed for e in res.exits])
    assert [line.get_ydata()[0] for line in art["limits"]] == [m.speed_range[1]]
    assert "exits" not in plot.plot_simulation(res, ax=_ax(), exits=False)


def test_simulation_result_plot_method(crossing_run):
    ax = _ax()
    art = crossing_run.plot(ax=ax, shade_regimes=False)
    assert art["nominal"].axes is ax and art["regimes"] == []


def test_save_simulation_figure(tmp_path, crossing_run, two_regimes):
    path = plot.save_simulation_figure([("one", crossing_run), ("two", crossing_run)],
                                       tmp_path / "sim.png")
    assert path == tmp_path / "sim.png"
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    path = plot.save_simulation_figure({"only": crossing_run}, tmp_path / "one.png", dpi=50,
                                       deviation=False, shade_regimes=False)
    assert path.stat().st_size > 0
    with pytest.raises(ParameterError, match="named_results is empty"):
        plot.save_simulation_figure([], tmp_path / "none.png")
    with pytest.raises(ParameterError, match=r"named_results\[0\] must be a \(name, "
                                             r"SimulationResult\) pair"):
        plot.save_simulation_figure([crossing_run], tmp_path / "bad.png")


@pytest.fixture(scope="module")
def narrow_run():
    """A real ship's band: the container ship to 120 rpm, 0.025 m/s wide at 12.5 m/s."""
    from fuzzyship.config import load_model

    ship = load_model(ROOT / "configs" / "container_ship.yaml")
    return ship.simulate(t=np.linspace(0.0, 1500.0, 301), u0=0.0, shaft_speed=2.0,
                         reference=True)


def test_under_intervals_the_reference_is_named_as_the_one_member_it_is():
    # a user's review: the mid-parameter ship was labelled "exact (non-linear)"
    from fuzzyship.config import load_model
    from fuzzyship.uncertainty import Uncertainty

    ship = load_model(ROOT / "configs" / "container_ship.yaml")
    family = Uncertainty(resistance_factor=(0.95, 1.05))
    res = ship.simulate(4e5, np.linspace(0.0, 600.0, 121), 5.0, uncertainty=family,
                        reference=True)
    plt.figure()
    art = plot.plot_simulation(res, deviation=True)
    assert art["reference"].get_label() == "exact, mid-parameter ship (one member)"
    assert plt.gca().get_ylabel() == "speed minus the mid-parameter ship [m/s]"
    plt.close("all")


def test_result_plot_shows_the_band_in_a_deviation_panel_by_default(narrow_run):
    """Issue 12, item 6: ``res.plot()`` drew a 0.05 m/s band on an 11 m/s curve, where it
    is invisible, and its legend still said "guaranteed band"."""
    plt.figure()
    art = narrow_run.plot()
    top, bottom = art["axes"]
    assert plt.gcf().axes == [top, bottom]
    dev = art["deviation"]
    np.testing.assert_allclose(dev["upper"].get_ydata(), narrow_run.upper - narrow_run.reference)
    np.testing.assert_allclose(dev["lower"].get_ydata(), narrow_run.lower - narrow_run.reference)
    np.testing.assert_array_equal(dev["reference"].get_ydata(), 0.0)
    assert bottom.get_ylabel() == "speed minus exact [m/s]"
    # the band fills the deviation panel: visible
    low, high = bottom.get_ylim()
    assert np.max(narrow_run.width) > 0.3 * (high - low)
    # and on the speed panel, the legend does not promise a band one cannot see
    label = art["band"].get_label()
    assert "too close to see" in label and "(see below)" in label
    assert dev["band"].get_label() == "guaranteed band [lower, upper]"
    assert bottom.get_legend() is None and top.get_legend() is not None


def test_one_axes_gets_one_panel_whose_legend_tells_the_truth(narrow_run, crossing_run):
    art = plot.plot_simulation(narrow_run, ax=_ax())
    assert "deviation" not in art and "too close to see here" in art["band"].get_label()
    wide = plot.plot_simulation(crossing_run, ax=_ax())  # 0.1 m/s tolerance on 4 m/s
    assert wide["band"].get_label() == "guaranteed band [lower, upper]"
    two = plot.new_figure(nrows=2)[1]
    art = plot.plot_simulation(narrow_run, ax=two)
    assert art["axes"] == tuple(two)
    with pytest.raises(ParameterError, match="deviation is chosen by the axes"):
        plot.plot_simulation(narrow_run, ax=two, deviation=True)


def test_deviation_without_a_reference_is_from_the_middle_of_the_band(two_regimes):
    m = two_regimes
    res = m.simulate(float(m.thrust_for_speed(3.0)), np.linspace(0, 100, 101), u0=0.5)
    art = plot.plot_simulation(res, ax=_ax(), deviation=True)
    mid = 0.5 * (res.lower + res.upper)
    np.testing.assert_allclose(art["nominal"].get_ydata(), res.nominal - mid)
    np.testing.assert_allclose(art["upper"].get_ydata(), -art["lower"].get_ydata())
    assert art["nominal"].axes.get_ylabel() == "speed minus mid-band [m/s]"


def test_speed_unit_converts_with_the_config_factors(crossing_run):
    from fuzzyship.config import KNOT, UNITS

    assert plot.unit_spec("knots") == ("knots", UNITS["speed"]["knots"])
    assert plot.unit_spec(None, "force") == ("N", 1.0)
    assert plot.unit_spec(("kn", KNOT)) == ("kn", KNOT)
    ax = _ax()
    art = plot.plot_simulation(crossing_run, ax=ax, speed_unit="knots")
    np.testing.assert_allclose(art["nominal"].get_ydata(), crossing_run.nominal / KNOT)
    assert ax.get_ylabel() == "speed u [knots]"
    with pytest.raises(ParameterError, match="unknown speed unit 'furlongs'"):
        plot.unit_spec("furlongs")
    with pytest.raises(ParameterError, match="pair"):
        plot.unit_spec(("kn", -1.0))


def test_inputs_strip_draws_thrust_and_shaft_speed(crossing_run, tmp_path):
    t = crossing_run.t
    ax = _ax()
    art = plot.plot_inputs(t, ax=ax, thrust=np.full(t.shape, 2e4),
                           shaft_speed=np.linspace(0, 1.0, t.size), force_unit="kN")
    np.testing.assert_allclose(art["thrust"].get_ydata(), 20.0)
    np.testing.assert_allclose(art["shaft_speed"].get_ydata(), np.linspace(0, 60, t.size))
    assert art["axes"][0] is ax and art["axes"][1] is not ax  # shaft speed on a twin axis
    assert ax.get_ylabel() == "net thrust [kN]"
    assert art["axes"][1].get_ylabel() == "shaft speed [rev/min]"
    with pytest.raises(ParameterError, match="give thrust"):
        plot.plot_inputs(t, ax=_ax())
    path = plot.save_simulation_figure(
        [("a", crossing_run), ("b", crossing_run)], tmp_path / "in.png", speed_unit="knots",
        inputs=[{"thrust": np.full(t.shape, 1.0)}, None])
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ParameterError, match="inputs needs one entry per result"):
        plot.save_simulation_figure([("a", crossing_run)], tmp_path / "x.png", inputs=[])


def test_paper_figures_are_built_here_not_in_the_paper_module(tmp_path):
    figures = plot.paper_figures(num=41)
    assert list(figures) == ["fig_1_1", "fig_2_1"]
    for name, fig in figures.items():
        assert fig.axes[0].get_title().startswith("Fig. " + name[4:].replace("_", "."))
        assert plot.save_figure(fig, tmp_path / f"{name}.png").stat().st_size > 1000


# -- partitions ----------------------------------------------------------------------


def test_band_vs_rules_minimal_never_above_uniform():
    ax = _ax()
    art = plot.plot_band_vs_rules(paper.CURVE, 1.0, 4.0, [0.45, 0.05, 0.01], ax=ax)
    assert set(art) == {"minimal", "uniform"} and len(ax.lines) == 2
    n_min, band_min = art["minimal"].get_data()
    n_uni, band_uni = art["uniform"].get_data()
    np.testing.assert_array_equal(n_min, n_uni)
    assert n_min[0] == 1 and band_min[0] == pytest.approx(0.45) == band_uni[0]  # Table 2.1
    assert np.all(band_min <= band_uni * (1 + 1e-12))
    assert np.all(np.diff(band_min) < 0)
    # the plotted minimal band is reachable with that many sub-intervals
    for n, band in zip(n_min, band_min, strict=True):
        assert len(partition(paper.CURVE, 1.0, 4.0, band)) - 1 <= n
    assert ax.get_xscale() == ax.get_yscale() == "log"
    assert "[m/s]" in ax.get_ylabel()


@pytest.mark.parametrize("bad", [[], [0.1, -0.1], [[0.1]], [np.nan]])
def test_band_vs_rules_refuses_bad_tolerances(bad):
    with pytest.raises(ParameterError, match="tolerances must be a non-empty 1-D array of "
                                             "positive speeds"):
        plot.plot_band_vs_rules(paper.CURVE, 1.0, 4.0, bad, ax=_ax())


# -- tuning --------------------------------------------------------------------------


def test_tuning_on_two_axes(report):
    fig, axes = plot.new_figure(nrows=2, sharex=True)
    art = report.plot(ax=axes)
    n = len(report.model_before.regimes)
    assert len(art["before"]) == len(art["after"]) == n
    assert art["axes"] == tuple(axes)
    assert len(axes[0].lines) == 2 * n and len(axes[1].lines) == 3  # before, after, zero
    u = art["error_after"].get_xdata()
    after = report.model_after
    np.testing.assert_allclose(art["error_after"].get_ydata(),
                               after.resistance(u) - after.curve(u), atol=1e-9)
    np.testing.assert_allclose(art["after"][0].get_ydata(), after.regimes[0].membership(u))
    assert art["before"][0].get_linestyle() == "--"
    assert report.objective in axes[0].get_title()


def test_tuning_on_one_axes_uses_a_twin(report):
    fig, ax = plot.new_figure()
    art = plot.plot_tuning(report, ax=ax)
    assert art["axes"][0] is ax and len(fig.axes) == 2
    assert art["error_before"].axes is art["axes"][1]


def test_tuning_on_the_pyplot_figure(report):
    fig = plt.figure()
    art = plot.plot_tuning(report)
    assert len(fig.axes) == 2 and set(art["axes"]) == set(fig.axes)


def test_tuning_refuses_three_axes(report):
    fig, axes = plot.new_figure(nrows=3)
    with pytest.raises(ParameterError, match="ax must be None, one Axes or two Axes"):
        plot.plot_tuning(report, ax=axes)


# -- paper figures and the bounds' .plot() ---------------------------------------------


def test_bounds_result_plot_labels_breakpoints():
    res = paper.subinterval_result(np.linspace(0.0, 4.0, 41))
    art = res.plot(ax=_ax())
    assert art["breakpoints"][0].get_label() == "sub-interval ends"
    assert all(b.get_label().startswith("_") for b in art["breakpoints"][1:])


def test_new_figure_grid():
    fig, ax = plot.new_figure()
    assert len(fig.axes) == 1
    fig, axes = plot.new_figure(nrows=2, ncols=2)
    assert axes.shape == (2, 2)


# -- separation of plotting and computation ------------------------------------------

COMPUTATION_MODULES = [
    "fuzzyship", "fuzzyship.curves", "fuzzyship.linearize", "fuzzyship.partition",
    "fuzzyship.bounds", "fuzzyship.paper", "fuzzyship.membership", "fuzzyship.model",
    "fuzzyship.simulate", "fuzzyship.propulsion", "fuzzyship.manoeuvres",
    "fuzzyship.config", "fuzzyship.tune", "fuzzyship.cli",
]


def test_computation_modules_do_not_load_matplotlib():
    present = [m for m in COMPUTATION_MODULES if importlib.util.find_spec(m) is not None]
    code = ("import importlib, sys\n"
            f"for name in {present!r}:\n"
            "    importlib.import_module(name)\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib')[:3])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]", f"importing {present} loaded {out.stdout.strip()}"


def _imports_matplotlib(source: str) -> list[int]:
    lines = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            names = [node.module or ""]
        else:
            continue
        if any(n == "matplotlib" or n.startswith("matplotlib.") for n in names):
            lines.append(node.lineno)
    return lines


def test_only_plot_module_imports_matplotlib():
    offenders = {p.name: _imports_matplotlib(p.read_text(encoding="utf-8"))
                 for p in sorted(SRC.glob("*.py")) if p.name != "plot.py"}
    offenders = {k: v for k, v in offenders.items() if v}
    assert not offenders, f"matplotlib imported outside plot.py (file: lines): {offenders}"


# -- the gallery -----------------------------------------------------------------------


def test_gallery_script_writes_every_figure(tmp_path):
    spec = importlib.util.spec_from_file_location("make_gallery", ROOT / "docs" / "make_gallery.py")
    gallery = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gallery)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DomainWarning)
        paths = gallery.main(tmp_path)
    assert sorted(p.stem for p in paths) == sorted(gallery.NAMES)
    for p in paths:
        assert p.parent == tmp_path and p.read_bytes()[:4] == b"\x89PNG"


# -- trial fits --------------------------------------------------------------------------


@pytest.fixture(scope="module")
def trial_fit():
    """Three thrust runs of R = 10 u^2 N, m = 1000 kg, 0.01 m/s noise, fitted."""
    from fuzzyship.fit import TrialRun, fit_trial, simulate_run

    rng = np.random.default_rng(3)
    t = np.arange(0.0, 60.01, 1.0)
    runs = []
    for name, u0, thrust in (("push.csv", 0.0, np.full(t.size, 90.0)),
                             ("half.csv", 1.0, np.full(t.size, 40.0)),
                             ("coast.csv", 3.0, np.zeros(t.size))):
        clean = TrialRun(t, np.zeros_like(t), thrust=thrust)
        u = simulate_run(clean, PowerLaw(10.0, 2.0), 1000.0, u0=u0)
        runs.append(TrialRun(t, u + rng.normal(0.0, 0.01, t.size), thrust=thrust,
                             name=f"/some/folder/{name}"))
    return fit_trial(runs)


def test_trial_run_draws_measured_dots_fitted_line_and_residuals(trial_fit):
    fig, (ax, res_ax) = plot.new_figure(nrows=2, sharex=True)
    art = plot.plot_trial_run(trial_fit, 1, ax=ax, residual_ax=res_ax, num=50)
    assert set(art) == {"measured", "fitted", "residual", "zero"}
    run = trial_fit.runs[1]
    np.testing.assert_array_equal(art["measured"].get_xdata(), run.time)
    np.testing.assert_array_equal(art["measured"].get_ydata(), run.speed)
    assert art["measured"].get_linestyle() == "None"  # dots
    t_line, u_line = (np.asarray(a) for a in art["fitted"].get_data())
    assert t_line[0] == run.time[0] and t_line[-1] == run.time[-1]
    assert np.all(np.isin(run.time, t_line)) and t_line.size >= 50
    np.testing.assert_allclose(np.interp(run.time, t_line, u_line), trial_fit.simulate()[1],
                               atol=1e-8)
    np.testing.assert_allclose(art["residual"].get_ydata(), trial_fit.residuals()[1],
                               atol=1e-8)
    assert ax.get_title() == "half.csv"  # the file name, without its folder
    assert res_ax.get_ylabel() == "residual [m/s]" and ax.get_ylabel() == "speed u [m/s]"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == [f"measured ({run.time.size} samples)",
                      f"fitted model (RMS {trial_fit.run_residuals[1]:.3g} m/s)"]


def test_trial_run_without_a_residual_panel_and_bad_arguments(trial_fit):
    ax = _ax()
    art = plot.plot_trial_run(trial_fit, -1, ax=ax)
    assert set(art) == {"measured", "fitted"} and ax.get_xlabel() == "time t [s]"
    with pytest.raises(ParameterError, match=r"run must be an index into fit.runs \(0 to 2\), "
                                             r"got 3"):
        plot.plot_trial_run(trial_fit, 3, ax=_ax())
    with pytest.raises(ParameterError, match="num must be an integer >= 2, got 1"):
        plot.plot_trial_run(trial_fit, 0, ax=_ax(), num=1)
    with pytest.raises(ParameterError, match="residual_ax must be a matplotlib Axes"):
        plot.plot_trial_run(trial_fit, 0, ax=_ax(), residual_ax="below")


def test_trial_fit_figure_has_a_speed_and_a_residual_panel_per_run(trial_fit):
    fig = plot.trial_fit_figure(trial_fit, num=20)
    assert isinstance(fig, matplotlib.figure.Figure)
    visible = [a for a in fig.axes if a.get_visible()]
    assert len(fig.axes) == 8 and len(visible) == 6  # 2 columns: one pair left blank
    assert [a.get_title() for a in visible[::2]] == ["push.csv", "half.csv", "coast.csv"]
    title = fig._suptitle.get_text()
    assert title.startswith("power fit: R = ") and "m = " in title and "(fitted)" in title
    assert f"RMS residual {trial_fit.residual:.3g} m/s over 3 run(s)" in title
    one_row = plot.trial_fit_figure(trial_fit, columns=5, num=20)
    assert len(one_row.axes) == 6 and all(a.get_visible() for a in one_row.axes)
    with pytest.raises(ParameterError, match="columns must be an integer >= 1, got 0"):
        plot.trial_fit_figure(trial_fit, columns=0)
    # in a file's units (a units review: fuzzyship fit --plot drew a knots file in SI)
    knots = plot.trial_fit_figure(trial_fit, num=20, speed_unit="knots", mass_unit="tonnes")
    speeds, residuals = knots.axes[0], knots.axes[1]
    assert speeds.get_ylabel() == "speed u [knots]" and residuals.get_ylabel() == \
        "residual [knots]"
    measured = speeds.lines[0].get_ydata()
    np.testing.assert_allclose(measured, trial_fit.runs[0].speed / (1852.0 / 3600.0))
    title = knots._suptitle.get_text()
    assert f"m = {trial_fit.mass / 1000.0:.5g} tonnes" in title and "(u in m/s)" in title


def test_save_trial_fit_figure_writes_the_file(trial_fit, tmp_path):
    path = plot.save_trial_fit_figure(trial_fit, tmp_path / "fit.png", dpi=60, num=20)
    assert path == tmp_path / "fit.png" and path.read_bytes()[:4] == b"\x89PNG"


def test_plot_episode_draws_band_about_the_nominal():
    t = np.arange(6.0)
    nominal = 0.5 * t
    arts = plot.plot_episode(t, nominal, nominal - 0.01 * t, nominal + 0.02 * t,
                             np.full(6, 2.0), thrust=[1e5, 2e5, 3e5, 4e5, 5e5],
                             speed_range=(0.0, 5.0))
    assert len(arts["axes"]) == 3
    # the middle panel is the band about the nominal, at its own width
    (path,) = arts["deviation"].get_paths()
    lows, highs = path.vertices[:, 1].min(), path.vertices[:, 1].max()
    assert lows == pytest.approx(-0.05) and highs == pytest.approx(0.10)
    # each step's thrust held to its end, in kN
    np.testing.assert_allclose(arts["thrust"].get_ydata(), [100, 200, 300, 400, 500, 500])
    assert arts["axes"][2].get_ylabel() == "thrust [kN]"
    with pytest.raises(ParameterError, match="ax must be None or 2 Axes"):
        plot.plot_episode(t, nominal, nominal, nominal, nominal, ax=[plt.gca()])
    frame = plot.episode_frame(t, nominal, nominal, nominal, nominal, dpi=50)
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8


def test_legends_stay_inside_a_plain_figure(two_regimes):
    # a new user's review: saved with a plain savefig (no tight bbox, as Jupyter uses),
    # the memberships' legend sat outside the axes and was cut to "ma", "sea", "rul"
    fig, ax = plt.subplots()
    plot.plot_memberships(two_regimes, ax)
    fig.canvas.draw()
    box = ax.get_legend().get_window_extent()
    figure_box = fig.bbox
    assert figure_box.x0 <= box.x0 and box.x1 <= figure_box.x1
    assert figure_box.y0 <= box.y0 and box.y1 <= figure_box.y1
    # and above the curves, which reach 1
    assert ax.get_ylim()[1] > 1.08


def test_a_reused_renderer_draws_what_a_new_one_draws():
    # frames now empty and reuse the same axes (half the time of new ones): each must
    # still be the frame a new renderer draws, whatever the frame before it held
    from fuzzyship.plot import EpisodeRenderer

    def episode(k, n):
        t = np.linspace(0.0, 2.0 * n, n + 1)
        nominal = k * np.sqrt(t)
        return t, nominal, nominal - 0.1 * k, nominal + 0.05, np.full_like(t, 10.0 / k)

    start = tuple(np.array([v]) for v in (0.0, 0.0, 0.0, 0.0, 10.0))
    frames = [  # (arguments, keywords): three panels, two, a start with no thrust yet
        (episode(1.0, 200), {"thrust": np.full(201, 1e5), "speed_range": (0.0, 17.0)}),
        (episode(3.0, 20), {"thrust": np.full(21, -3e5), "speed_range": (0.0, 17.0)}),
        (start, {"thrust": np.array([np.nan]), "speed_range": (0.0, 17.0)}),
        (episode(2.0, 50), {"speed_range": (0.0, 17.0)}),
        (episode(1.5, 50), {}),
    ]
    reused = EpisodeRenderer()
    kept = []
    for args, kwargs in frames:
        assert np.array_equal(reused(*args, **kwargs), EpisodeRenderer()(*args, **kwargs))
        kept.append(reused.figure.axes[0])
    # the same axes while the panels stay three, new ones when they change
    assert kept[0] is kept[1] is kept[2] and kept[3] is not kept[2] and kept[4] is kept[3]


def test_a_batchs_plot_names_its_scenario():
    # a new user's review: res.plot() of three scenarios drew the first without a word
    import fuzzyship as fs

    ship = fs.load_model(Path(__file__).parents[1] / "configs" / "container_ship.yaml")
    t = np.linspace(0.0, 100.0, 11)
    batch = ship.simulate(1e6, t, np.array([0.0, 5.0, 10.0]))
    art = plot.plot_simulation(batch, plt.figure().subplots(2, 1), scenario=2)
    assert art["axes"][0].get_title() == "scenario 2 of 3 (0-based)"
    one = plot.plot_simulation(ship.simulate(1e6, t, 0.0), plt.figure().subplots(2, 1))
    assert one["axes"][0].get_title() == ""
    # several on one Axes are listed (a maintainer's review); a caller's title is kept
    shared = plt.figure().subplots()
    for i in (0, 2):
        plot.plot_simulation(batch, shared, scenario=i)
    assert shared.get_title() == "scenarios 0, 2 of 3 (0-based)"
    titled = plt.figure().subplots()
    titled.set_title("mine")
    plot.plot_simulation(batch, titled, scenario=1)
    assert titled.get_title() == "mine"
    plt.close("all")


def test_the_deviation_panel_stops_at_a_range_exit():
    # a new user's review: after an exit the held lines minus an exact speed running on
    # to 123 m/s spanned -105 m/s, and the band vanished
    import warnings

    import fuzzyship as fs

    ship = fs.load_model(Path(__file__).parents[1] / "configs" / "container_ship.yaml")
    t = np.linspace(0.0, 100.0, 201)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DomainWarning)
        res = ship.simulate(1e8, t, 10.0, reference=True)
    first_exit = min(e.time for e in res.exits)
    art = plot.plot_simulation(res, plt.figure().subplots(2, 1))
    bottom = art["axes"][1]
    assert np.ptp(bottom.get_ylim()) < 0.01  # the band's scale, not the exact's run-on
    assert np.all(np.isnan(art["deviation"]["nominal"].get_ydata()[t > first_exit]))
    assert art["deviation"]["limits"][0].get_xdata()[0] == first_exit
    plt.close("all")
