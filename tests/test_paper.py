"""The worked example of Mielewczyk (2013) against its printed Tables 2.1-2.4.

Reference: A. Mielewczyk, "Linearization of the ship equations of motion", Journal of
KONES Powertrain and Transport 20(2), 2013, pp. 269-275, Sect. 2.1, eqs. (2.1)-(2.30).

The printed tables are the acceptance data (``fuzzyship.paper.PRINTED_ROWS``, typed in
from the paper). Every cell must be reproduced to its printed digits (speeds rounded
to 6 decimals, i.e. within 2e-6 and in fact within 5e-7; yd to 5; β truncated to 2),
except the documented disagreements in ``fuzzyship.paper.DISAGREEMENTS``, which are
asserted to disagree by more than the rounding and by exactly the recorded amount.
"""

from __future__ import annotations

import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from numpy.polynomial import Polynomial
from scipy.integrate import solve_ivp

from fuzzyship import ParameterError, linearize, paper
from fuzzyship.bounds import linear_solution, particular_solution

DOCS = Path(__file__).resolve().parents[1] / "docs" / "paper.md"
SPEED_COLUMNS = ("lower", "upper", "band", "estimate", "exact")
LISTED = {(d.table, d.column, d.t): d for d in paper.DISAGREEMENTS}


@pytest.fixture(scope="module", params=paper.TABLES, ids=lambda n: f"Table {n}")
def table_pair(request):
    """(name, printed, computed) for Tables 2.1 (eqs. 2.7-2.9), 2.2 (2.15-2.17),
    2.3 (2.20-2.25) and 2.4 (2.26-2.30)."""
    name = request.param
    return name, paper.printed_table(name), paper.table(name)


# -- the printed tables ---------------------------------------------------------------


@pytest.mark.parametrize("column", paper.COLUMNS[1:])
def test_table_column_reproduces_printed_digits(table_pair, column):
    name, printed, computed = table_pair
    np.testing.assert_array_equal(computed["t"], printed["t"])
    dec = paper.DECIMALS[column]
    for t, p, c in zip(printed["t"], printed[column], computed[column], strict=True):
        if math.isnan(p):  # blank in the paper
            assert math.isnan(c), f"Table {name} {column} t={t}: blank printed, got {c}"
            continue
        ok = paper.reproduces(c, p, dec, truncated=column == "beta_percent")
        entry = LISTED.get((name, column, float(t)))
        if entry is None:
            assert ok, f"Table {name} {column} t={t}: printed {p}, computed {c:.8f}"
            if column != "beta_percent":
                assert abs(c - p) <= max(2e-6, 0.5 * 10.0**-dec + 1e-12)
        else:  # a documented disagreement: it must really disagree, as recorded
            assert not ok, f"Table {name} {column} t={t} now agrees; remove it from DISAGREEMENTS"
            assert entry.printed == p
            assert c == pytest.approx(entry.computed, abs=5e-8)
            assert abs(c - p) > 0.5 * 10.0**-dec


def test_beta_is_printed_truncated_not_rounded():
    # e.g. Table 2.1 t = 0.20: β = 6.3269 is printed 6.32; Table 2.3 t = 0.80: 1.5082 -> 1.50
    comp = paper.table("2.1")["beta_percent"]
    assert comp[1] == pytest.approx(6.3269, abs=1e-4)
    assert paper.printed_table("2.1")["beta_percent"][1] == 6.32
    assert paper.table("2.3")["beta_percent"][5] == pytest.approx(1.5082, abs=1e-4)


def test_mismatches_are_exactly_the_documented_disagreements():
    found = {(tab, col, t) for tab, col, t, _, _ in paper.mismatches("paper")}
    listed = {(d.table, d.column, d.t) for d in paper.DISAGREEMENTS}

    def key(k):
        return (k[0], k[1], -1.0 if math.isnan(k[2]) else k[2])

    assert {key(k) for k in found} == {key(k) for k in listed}
    for tab, col, t, p, c in paper.mismatches("paper"):
        d = next(d for d in paper.DISAGREEMENTS if key((d.table, d.column, d.t)) == key(
            (tab, col, t)))
        assert d.printed == p and c == pytest.approx(d.computed, abs=5e-8), d


def test_table_2_1_upper_is_eq_2_8_with_D_2_524():
    # the documented reason for the Y disagreements: printed Y = (2.8) with D = 2.524
    lin = linearize(paper.CURVE, 1.0, 4.0)
    q = particular_solution(paper.THRUST, lin.slope, lin.lower_intercept)
    wrong = linear_solution(paper.THRUST, lin.slope, lin.lower_intercept, 0.0,
                            2.524 + q(0.0))
    printed = paper.printed_table("2.1")
    np.testing.assert_allclose(wrong(printed["t"]), printed["upper"], atol=5.1e-7)
    diff = printed["upper"] - paper.table("2.1")["upper"]
    np.testing.assert_allclose(diff, -0.01 * np.exp(-5 * printed["t"]), atol=6e-7)


def test_row_0_269766_was_evaluated_at_0_2697658():
    # the documented reason for Table 2.2/2.3's 2.000001 at t = 0.269766
    v = paper._visits("paper")
    assert round(float(v["2.2"].lower(0.2697658)), 6) == 2.000001
    assert round(float(v["2.2"].upper(0.2697658)), 6) == 2.133651
    assert round(float(v["2.3"].upper(0.2697658)), 6) == 2.176689


def test_band_t0_is_the_earliest_entry():
    # Table 2.3: 2Δ2 = 0.008527 at t = 0.328201 needs t0 = 0.269766 (the secant's
    # crossing); from the tangent's own crossing it would be 0.
    lo = paper._lines(0)
    assert round(float(lo.band(0.328201, 0.269766)), 6) == 0.008527
    assert float(lo.band(0.328201, 0.328201)) == 0.0
    # Table 2.4: 2Δ3 = 0.042323 at t = 2.012910 needs t0 = 1.964085 (the tangent's)
    hi = paper._lines(1)
    assert round(float(hi.band(2.012910, 1.964085)), 6) == 0.042323


def test_table_2_4_headers_are_swapped():
    printed = paper.printed_table("2.4")
    assert paper.PRINTED_HEADERS["2.4"]["lower"] == "Y3"
    assert np.all(printed["lower"] < printed["upper"])
    # the column headed "Y3" starts from 2 at the secant's re-entry time 2.012910
    assert printed["lower"][1] == 2.0 and printed["t"][1] == 2.012910
    # and y3 + Δ3 is built on it
    np.testing.assert_allclose(printed["estimate"][1:],
                               printed["lower"][1:] + printed["band"][1:] / 2, atol=1.1e-6)


def test_exact_variant_differs_only_by_the_papers_rounding():
    # d1, D1 rounded to 4 decimals and switching times ~5e-6 s off move the table
    # values by at most 3.1e-5 m/s
    for name in paper.TABLES:
        comp, pr = paper.table(name, "exact"), paper.printed_table(name)
        for col in SPEED_COLUMNS:
            for t, p, c in zip(pr["t"], pr[col], comp[col], strict=True):
                if math.isnan(p) or (name, col, float(t)) in LISTED:
                    continue
                assert abs(c - p) <= 3.1e-5, (name, col, t, p, c)


# -- constants and switching times ----------------------------------------------------


def test_constants_paper_variant_reproduce_printed():
    # d, D (2.7, 2.8), d1, D1 (2.15, 2.16), d2, D2 (2.23, 2.24), d3, D3 (2.27, 2.28)
    const = paper.integration_constants("paper")
    for key, printed in paper.PRINTED_CONSTANTS.items():
        assert round(const[key], paper.CONSTANT_DECIMALS[key]) == pytest.approx(printed), key


def test_constants_exact_variant():
    const = paper.integration_constants("exact")
    assert const["d"] == pytest.approx(2.984, abs=1e-12)
    assert const["D"] == pytest.approx(2.534, abs=1e-12)
    assert round(const["d1"], 4) == 2.4907 and round(const["D1"], 4) == 2.3241
    assert round(const["D3"]) == -27520
    # these depend on the switching times, which the paper printed ~5e-6 s off
    assert const["D2"] == pytest.approx(2.449332, abs=5e-5)
    assert const["d2"] == pytest.approx(2.148972, abs=2e-5)
    assert const["d3"] == pytest.approx(-12791, abs=1.0)


def test_switching_times_computed_within_1e_5_of_printed():
    # eqs. (2.22), (2.24), (2.27), (2.28)
    times = paper.switching_times()
    for key, printed in paper.PRINTED_SWITCHING_TIMES.items():
        assert times[key] == pytest.approx(printed, abs=1e-5), key
    assert times["secant_down"] < times["tangent_down"] < times["tangent_up"] < times[
        "secant_up"]


def test_switching_times_paper_variant():
    times = paper.switching_times("paper")
    # with d1 = 2.4907 the secant crosses at the printed 0.269766 (eq. 2.22) ...
    assert round(times["secant_down"], 6) == 0.269766
    assert round(times["tangent_up"], 6) == 1.964085
    # ... the other two are documented disagreements
    assert times["tangent_down"] == pytest.approx(0.3282086, abs=1e-7)
    assert times["secant_up"] == pytest.approx(2.0129058, abs=1e-7)


# -- the exact solution (2.9) ----------------------------------------------------------


def test_exact_solution_solves_eq_2_1():
    t = np.linspace(0, 4, 41)
    sol = solve_ivp(lambda s, y: [s * s + 1 - y[0] ** 2], (0, 4), [4.0], method="DOP853",
                    rtol=1e-12, atol=1e-13, dense_output=True)
    np.testing.assert_allclose(paper.exact_solution(t), sol.sol(t)[0], atol=1e-9)
    assert paper.exact_solution(0.0) == 4.0


def test_exact_solution_lies_between_the_bounds():
    t = np.linspace(0, 3.7, 75)  # before Y leaves [1, 4] at 3.765 s
    one = paper.single_range_bounds(t)
    sub = paper.subinterval_result(t)
    yd = paper.exact_solution(t)
    for res in (one, sub):
        assert np.all(res.lower <= yd + 1e-12) and np.all(yd <= res.upper + 1e-12)


def test_after_a_switch_only_the_bounds_bound_the_error():
    # a referee: eq. (1.17) assumes both bounds start from one speed at t0; after the
    # switch at 0.269766 s they do not, and the estimate's band misses the exact speed
    t = np.linspace(0.27, 0.65, 39)
    sub = paper.subinterval_result(t)
    yd = paper.exact_solution(t)
    outside = np.abs(yd - sub.estimate) > sub.band / 2
    assert np.all(outside)  # the printed band bounds nothing here
    # by far near the switch: 0.0009 % printed at 0.27 s against 3.9 %
    assert abs(yd[0] - sub.estimate[0]) / sub.estimate[0] > 1000 * sub.beta_percent[0] / 100
    # while the bounds hold, and their difference bounds the error
    assert np.all(sub.lower <= yd) and np.all(yd <= sub.upper)
    assert np.all(yd - sub.lower <= sub.difference)


# -- API, docs, CLI -------------------------------------------------------------------


def test_tables_are_read_only_with_all_columns():
    tab = paper.table("2.2")
    assert set(tab) == set(paper.COLUMNS)
    with pytest.raises(ValueError, match="read-only"):
        tab["lower"][0] = 0.0
    with pytest.raises(ValueError, match="read-only"):
        paper.printed_table("2.2")["t"][0] = 0.0


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: paper.table("2.5"), "table must be '2.1', '2.2', '2.3' or '2.4', got '2.5'"),
        (lambda: paper.printed_table(2.1), "table must be"),
        (lambda: paper.table("2.1", "rounded"), "variant must be 'paper' or 'exact'"),
        (lambda: paper.switching_times("printed"), "variant must be"),
        (lambda: paper.integration_constants("x"), "variant must be"),
    ],
)
def test_bad_inputs(call, match):
    with pytest.raises(ParameterError, match=match):
        call()


def test_docs_hold_the_generated_disagreement_table():
    text = DOCS.read_text(encoding="utf-8")
    assert paper.disagreement_markdown() in text, "regenerate the table in docs/paper.md"
    assert paper.deviation_markdown("exact") in text, "regenerate the table in docs/paper.md"


def test_paper_module_does_not_import_matplotlib():
    code = "import sys, fuzzyship.paper; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_report_holds_tables_constants_and_exits():
    text = paper.report()
    assert "Table 2.4 (its headers Y3 and y3 are printed swapped)" in text
    assert "2.990883 [2.996949]" in text  # printed [computed]
    assert "Y leaves [1, 4] at 3.7651 s (single range) and 3.9046 s (sub-intervals)" in text
    assert "variant='exact'" in paper.report("exact")
    with pytest.raises(ParameterError, match="variant"):
        paper.report("rounded")


def test_paper_module_does_no_file_io_or_printing():
    """Issue 12, item 7: the report is returned; the CLI prints it and saves the figures
    (fuzzyship.plot.paper_figures)."""
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(paper))
    calls = {node.func.id for node in ast.walk(tree)
             if isinstance(node, ast.Call) and isinstance(node.func, ast.Name)}
    attrs = {node.attr for node in ast.walk(tree) if isinstance(node, ast.Attribute)}
    assert not {"print", "open"} & calls
    assert not {"mkdir", "savefig", "save_figure", "write_text"} & attrs
    assert not hasattr(paper, "main")


def test_the_paper_uses_no_deprecated_name():
    paper._cached_visits.cache_clear()  # recompute everything under the filter
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message=".*deprecated and will be removed",
                                category=DeprecationWarning)
        paper.report("exact")
        for variant in paper.VARIANTS:
            paper.mismatches(variant)


@pytest.mark.parametrize(("old", "new"), [("FORCING", "THRUST"), ("INITIAL_SPEED", "U0")])
def test_deprecated_constant_names_warn_and_are_the_new_ones(old, new):
    with pytest.warns(DeprecationWarning,
                      match=rf"fuzzyship.paper.{old} is deprecated .*; use fuzzyship.paper.{new}"):
        value = getattr(paper, old)
    assert value is getattr(paper, new)
    assert old not in paper.__all__ and new in paper.__all__
    with pytest.raises(AttributeError, match="has no attribute 'NO_SUCH_NAME'"):
        paper.NO_SUCH_NAME  # noqa: B018


def test_paper_thrust_and_u0_are_those_of_eq_2_1():
    assert paper.THRUST == Polynomial([1.0, 0.0, 1.0])  # T = 1 + t**2 [N]
    assert paper.U0 == 4.0
    one = paper.single_range_bounds([4.0])
    assert [(e.trajectory, e.speed) for e in one.exits] == [("upper", 4.0)]


def test_plot_functions_return_artists():
    from fuzzyship import plot

    fig, ax = plot.new_figure()
    art = plot.plot_linearization(paper.CURVE, linearize(paper.CURVE, 1, 4), ax=ax)
    assert {"curve", "secant", "tangent", "points", "labels"} <= set(art)
    assert [t.get_text() for t in art["labels"]] == ["A", "B", "C"]
    res = paper.subinterval_result(np.linspace(0, 4, 41))
    art = res.plot(ax=ax, exact=paper.exact_solution)
    assert len(art["breakpoints"]) == 3 and art["exact"] is not None
    with pytest.raises(ParameterError, match="exact must be a function of t or 41 values"):
        plot.plot_bounds(res, exact=[1.0, 2.0], ax=ax)
