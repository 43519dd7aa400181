"""The worked example of Mielewczyk (2013), Sect. 2: Tables 2.1-2.4 and Figs. 1.1, 2.1.

``dy/dt + y**2 = t**2 + 1``, ``y(0) = 4``, on ``1 <= y <= 4`` (eqs. 2.1-2.2), a unit
mass with ``R = y**2``. The exact solution is eq. (2.9),
``yd = t + 4 exp(-t**2) / (1 + 2 sqrt(pi) erf(t))``. In the package's names the force
``t**2 + 1`` [N] is :data:`THRUST` and ``y(0)`` [m/s] is :data:`U0`, the ``thrust`` and
``u0`` of :mod:`fuzzyship.bounds` and :func:`fuzzyship.simulate.simulate` (``FORCING``
and ``INITIAL_SPEED`` are deprecated aliases).

Everything here is computed by :mod:`fuzzyship.bounds` and :mod:`fuzzyship.linearize`;
only the paper's printed numbers (:data:`PRINTED_ROWS`, :data:`PRINTED_CONSTANTS`,
:data:`PRINTED_SWITCHING_TIMES`) are typed in, as acceptance data. Two ways of
evaluating the paper's formulas are offered:

``variant="paper"`` (default)
    The formulas as the paper printed and used them: ``d1 = 2.4907`` and
    ``D1 = 2.3241`` rounded to four decimals (eqs. 2.15-2.16), and the printed
    switching times 0.269766, 0.328201, 2.012910 and 1.964085 s as initial times of
    the later sub-intervals (eqs. 2.22-2.28). This reproduces the printed digits
    except for the entries in :data:`DISAGREEMENTS`.
``variant="exact"``
    Full-precision constants and switching times found by event detection
    (:func:`fuzzyship.bounds.subinterval_bounds`). It differs from the printed tables
    by up to about 3e-5 m/s, the effect of the paper's rounding.

Column formulas (``docs/paper.md`` gives the derivation from the printed digits):
``lower``/``upper`` are the closed forms (2.7)/(2.8), (2.15)/(2.16), (2.20)/(2.21) and
(2.26)/(2.27); ``band`` is eq. (1.17) with the sub-interval's lines and ``t0`` the
earliest time either bound entered the sub-interval; ``estimate = lower + band/2``;
``beta_percent = (band/2)/estimate*100``, printed *truncated* to two decimals;
``exact`` is eq. (2.9), printed to five decimals.
"""

from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import Polynomial
from scipy.special import erf

from .bounds import (
    BoundsResult,
    LinearSolution,
    bounding_solutions,
    linear_solution,
    particular_solution,
    subinterval_bounds,
)
from .curves import PowerLaw
from .errors import DomainWarning, ParameterError, join
from .linearize import Linearization, linearize

__all__ = [
    "CURVE",
    "THRUST",
    "U0",
    "SPEED_RANGE",
    "BREAKPOINTS",
    "TABLES",
    "COLUMNS",
    "PRINTED_ROWS",
    "PRINTED_HEADERS",
    "PRINTED_CONSTANTS",
    "PRINTED_SWITCHING_TIMES",
    "DECIMALS",
    "Disagreement",
    "DISAGREEMENTS",
    "exact_solution",
    "single_range_bounds",
    "subinterval_result",
    "integration_constants",
    "switching_times",
    "table",
    "printed_table",
    "reproduces",
    "mismatches",
    "disagreement_markdown",
    "deviation_markdown",
    "format_table",
    "report",
]

CURVE = PowerLaw(1.0, 2.0)  #: R = y**2, eq. (2.1)
THRUST = Polynomial([1.0, 0.0, 1.0])  #: the paper's force F = t**2 + 1 [N], eq. (2.1)
U0 = 4.0  #: initial speed y(0) [m/s], eq. (2.1)

#: Former names of :data:`THRUST` and :data:`U0`, deprecated (the names of
#: :mod:`fuzzyship.bounds` and :func:`fuzzyship.simulate.simulate` are used now).
_DEPRECATED = {"FORCING": "THRUST", "INITIAL_SPEED": "U0"}


def __getattr__(name):
    if name in _DEPRECATED:
        new = _DEPRECATED[name]
        warnings.warn(
            f"fuzzyship.paper.{name} is deprecated and will be removed in the next release; "
            f"use fuzzyship.paper.{new}",
            DeprecationWarning,
            stacklevel=2,
        )
        return globals()[new]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


SPEED_RANGE = (1.0, 4.0)  #: eq. (2.2) [m/s]
BREAKPOINTS = (1.2, 2.0, 4.0)  #: the sub-intervals of eq. (2.10) [m/s]

TABLES = ("2.1", "2.2", "2.3", "2.4")
COLUMNS = ("t", "lower", "upper", "band", "estimate", "exact", "beta_percent")
VARIANTS = ("paper", "exact")

# -- the printed numbers (acceptance data, typed in from the paper) -------------------

_ = math.nan
# Rows as printed: t, y, Y, 2Δ, y_śr, yd, β [%]. In Tables 2.2-2.4 the printed header
# lists β before yd but the data columns are yd then β (3.37547 is yd).
PRINTED_ROWS = {
    "2.1": [  # Tab. 2.1, eqs. (2.7), (2.8), (1.17), (2.9)
        (0.10, 2.819887, 2.990883, 0.177061, 2.908418, 2.93140, 3.04),
        (0.20, 2.105752, 2.386528, 0.284454, 2.247979, 2.34770, 6.32),
        (0.35, 1.531041, 1.901105, 0.371802, 1.716942, 1.85917, 10.82),
        (0.50, 1.270942, 1.683183, 0.413062, 1.477473, 1.59496, 13.97),
        (0.65, 1.164202, 1.596366, 0.432552, 1.380478, 1.45027, 15.66),
        (0.80, 1.134654, 1.576229, 0.441758, 1.355533, 1.38093, 16.29),
        (1.00, 1.156106, 1.603007, 0.446968, 1.379590, 1.36900, 16.19),
        (1.20, 1.215397, 1.664256, 0.448885, 1.439839, 1.42420, 15.58),
        (1.50, 1.347650, 1.797396, 0.449751, 1.572526, 1.59528, 14.30),
        (2.00, 1.656135, 2.106115, 0.449980, 1.881125, 2.01618, 11.96),
        (3.00, 2.576001, 3.026001, 0.450000, 2.801001, 3.00011, 8.03),
        (4.00, 3.896000, 4.346000, 0.450000, 4.121000, 4.00000, 5.45),
    ],
    "2.2": [  # Tab. 2.2, sub-interval [2, 4], eqs. (2.15)-(2.17)
        (0.05, 3.352054, 3.395300, 0.043197, 3.373653, 3.37547, 0.64),
        (0.10, 2.872296, 2.947530, 0.075198, 2.909895, 2.93140, 1.29),
        (0.15, 2.517319, 2.616251, 0.098905, 2.566772, 2.60123, 1.92),
        (0.20, 2.254999, 2.371487, 0.116468, 2.313233, 2.34770, 2.51),
        (0.25, 2.061537, 2.191031, 0.129478, 2.126276, 2.14823, 3.04),
        (0.269766, 2.000001, 2.133651, 0.133637, 2.066819, 2.08098, 3.23),
        (0.328201, 1.856600, 2.000014, 0.143405, 1.928302, 1.91236, 3.71),
    ],
    "2.3": [  # Tab. 2.3, sub-interval [1.2, 2], eqs. (2.20)-(2.25)
        (0.269766, 2.000001, 2.176689, _, _, 2.08098, _),
        (0.328201, 1.844918, 2.000000, 0.008527, 1.849182, 1.91236, 0.23),
        (0.35, 1.794623, 1.942625, 0.011322, 1.800284, 1.85917, 0.31),
        (0.50, 1.537874, 1.648516, 0.026067, 1.550907, 1.59496, 0.84),
        (0.65, 1.397085, 1.484609, 0.035190, 1.414680, 1.45027, 1.24),
        (0.80, 1.333411, 1.406630, 0.040836, 1.353829, 1.38093, 1.50),
        (1.00, 1.328319, 1.390563, 0.045168, 1.350903, 1.36900, 1.67),
        (1.20, 1.385349, 1.441805, 0.047452, 1.409075, 1.42420, 1.68),
        (1.50, 1.551377, 1.603849, 0.049024, 1.575889, 1.59528, 1.55),
        (1.80, 1.791244, 1.842191, 0.049626, 1.816058, 1.83476, 1.36),
        (1.964085, 1.949440, 2.000000, 0.049779, 1.974329, 1.98275, 1.26),
        (2.012910, 2.000004, 2.050483, _, _, 2.02827, _),
    ],
    "2.4": [  # Tab. 2.4, sub-interval [2, 4] again, eqs. (2.26)-(2.30); see PRINTED_HEADERS
        (1.964085, 1.945593, 2.000000, _, _, 1.98275, _),
        (2.012910, 2.000000, 2.082914, 0.042323, 2.021162, 2.02827, 1.04),
        (2.50, 2.408124, 2.570285, 0.159977, 2.488113, 2.50170, 3.21),
        (3.00, 2.842398, 3.008840, 0.166334, 2.925565, 3.00011, 2.84),
        (3.50, 3.356472, 3.523127, 0.166650, 3.439797, 3.50000, 2.42),
        (4.00, 3.953703, 4.120369, 0.166666, 4.037036, 4.00000, 2.06),
    ],
}
del _

#: The paper's column headers for our column names. Table 2.4 prints its headers
#: swapped: the column headed "Y3" holds the lower (secant) solution y3, which starts
#: from 2 at 2.012910 s, and "y3" the upper one.
PRINTED_HEADERS = {
    "2.1": {"lower": "y", "upper": "Y", "band": "2Δ", "estimate": "yśr", "exact": "yd",
            "beta_percent": "β [%]"},
    "2.2": {"lower": "y1", "upper": "Y1", "band": "2Δ1", "estimate": "y1śr", "exact": "yd",
            "beta_percent": "β1 [%]"},
    "2.3": {"lower": "y2", "upper": "Y2", "band": "2Δ2", "estimate": "y2śr", "exact": "yd",
            "beta_percent": "β2 [%]"},
    "2.4": {"lower": "Y3", "upper": "y3", "band": "2Δ3", "estimate": "y3śr", "exact": "yd",
            "beta_percent": "β3 [%]"},
}

#: Printed decimals of each column; β is printed truncated, the others rounded.
DECIMALS = {"lower": 6, "upper": 6, "band": 6, "estimate": 6, "exact": 5, "beta_percent": 2}

#: Constants as printed. The text lost every digit 6 and 7 (docs/paper.md); the restored
#: digit is marked in the comment: d2 is printed "2.14892", d3 "-1291", D3 "-2520".
PRINTED_CONSTANTS = {
    "d": 2.984,  # eq. (2.7)
    "D": 2.534,  # eq. (2.8)
    "d1": 2.4907,  # eq. (2.15)
    "D1": 2.3241,  # eq. (2.16)
    "d2": 2.148972,  # eq. (2.23), "2.14892": a 7 restored
    "D2": 2.449332,  # eq. (2.24)
    "d3": -12791.0,  # eq. (2.27), "-1291": a 7 restored
    "D3": -27520.0,  # eq. (2.28), "-2520": a 7 restored
}
CONSTANT_DECIMALS = {"d": 3, "D": 3, "d1": 4, "D1": 4, "d2": 6, "D2": 6, "d3": 0, "D3": 0}

#: Switching times as printed [s]: secant leaves [2, 4] (eq. 2.22), tangent leaves it
#: (eq. 2.24), tangent re-enters (eq. 2.28), secant re-enters (eq. 2.27).
PRINTED_SWITCHING_TIMES = {
    "secant_down": 0.269766,
    "tangent_down": 0.328201,
    "tangent_up": 1.964085,
    "secant_up": 2.012910,
}


# -- computation ----------------------------------------------------------------------


def exact_solution(t):
    """Exact solution of eq. (2.1), eq. (2.9): ``t + 4 exp(-t^2)/(1 + 2 sqrt(pi) erf(t))`` [m/s].

    Parameters
    ----------
    t : float or array_like
        Times [s].
    """
    t = np.asarray(t, dtype=float)
    return t + 4.0 * np.exp(-(t**2)) / (1.0 + 2.0 * math.sqrt(math.pi) * erf(t))


def _quiet(func, *args, **kwargs):
    # Y leaves [1, 4] at t = 3.77 s (single range) and 3.90 s (sub-intervals); the paper
    # keeps evaluating its formulas there. The exits stay recorded in the result.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DomainWarning)
        return func(*args, **kwargs)


def single_range_bounds(t) -> BoundsResult:
    """The bounds y and Y on the whole range ``[1, 4]`` (eqs. 2.3-2.8, Table 2.1),
    extrapolated past exits.

    Parameters
    ----------
    t : array_like
        Output times [s], >= 0.
    """
    lin = linearize(CURVE, *SPEED_RANGE)
    return _quiet(bounding_solutions, lin, THRUST, t, U0, extrapolate=True)


def subinterval_result(t) -> BoundsResult:
    """The bounds y and Y switching between ``[1.2, 2]`` and ``[2, 4]`` (eqs. 2.10-2.30,
    Fig. 2.1).

    Parameters
    ----------
    t : array_like
        Output times [s], >= 0.
    """
    return _quiet(subinterval_bounds, CURVE, BREAKPOINTS, THRUST, t, U0, extrapolate=True)


def _check_variant(variant):
    if variant not in VARIANTS:
        raise ParameterError(f"variant must be {join(VARIANTS)}, got {variant!r}")


def _lines(k: int) -> Linearization:
    """Lines of sub-interval k of eq. (2.10): 0 is [1.2, 2], 1 is [2, 4] (eqs. 2.11-2.12)."""
    return linearize(CURVE, BREAKPOINTS[k], BREAKPOINTS[k + 1])


def _from_constant(lin: Linearization, bound: str, constant: float) -> LinearSolution:
    """The solution ``constant*exp(-a t) + Q(t)`` of a printed constant (eqs. 2.15-2.16)."""
    c = lin.upper_intercept if bound == "lower" else lin.lower_intercept
    q = particular_solution(THRUST, lin.slope, c)
    return LinearSolution(lin.slope, c, 1.0, 0.0, constant + q(0.0), q)


@dataclass(frozen=True)
class _Visit:
    """One visit of the bound pair to a sub-interval: what a paper table evaluates."""

    lines: Linearization
    lower: LinearSolution
    upper: LinearSolution
    band_t0: float  # [s]


def _visits(variant: str) -> dict[str, _Visit]:
    """The solutions each table evaluates, keyed by table name."""
    _check_variant(variant)
    return dict(_cached_visits(variant))


@functools.cache
def _cached_visits(variant: str) -> dict[str, _Visit]:
    whole = linearize(CURVE, *SPEED_RANGE)
    one = single_range_bounds([4.0])
    visits = {"2.1": _Visit(whole, one.lower_segments[0].solution,
                            one.upper_segments[0].solution, 0.0)}
    hi, lo = _lines(1), _lines(0)
    if variant == "paper":
        ts = PRINTED_SWITCHING_TIMES
        y2 = linear_solution(THRUST, lo.slope, lo.upper_intercept, ts["secant_down"], 2.0)
        y3 = linear_solution(THRUST, hi.slope, hi.upper_intercept, ts["secant_up"], 2.0)
        visits["2.2"] = _Visit(hi, _from_constant(hi, "lower", PRINTED_CONSTANTS["d1"]),
                               _from_constant(hi, "upper", PRINTED_CONSTANTS["D1"]), 0.0)
        visits["2.3"] = _Visit(
            lo, y2, linear_solution(THRUST, lo.slope, lo.lower_intercept,
                                    ts["tangent_down"], 2.0), ts["secant_down"])
        visits["2.4"] = _Visit(
            hi, y3, linear_solution(THRUST, hi.slope, hi.lower_intercept,
                                    ts["tangent_up"], 2.0), ts["tangent_up"])
        return visits
    res = subinterval_result([4.0])
    for name, k in (("2.2", 0), ("2.3", 1), ("2.4", 2)):
        lseg, useg = res.lower_segments[k], res.upper_segments[k]
        visits[name] = _Visit(res.linearizations[lseg.index], lseg.solution, useg.solution,
                              min(lseg.visit_start, useg.visit_start))
    return visits


def integration_constants(variant: str = "paper") -> dict[str, float]:
    """The integration constants d, D, d1, D1, d2, D2, d3, D3 of eqs. (2.7)-(2.28) [m/s].

    With ``variant="paper"`` d1 and D1 are the printed (rounded) values and the later
    ones follow from the printed switching times; with ``"exact"`` all follow from
    ``y(0) = 4`` and the computed switching times.

    Parameters
    ----------
    variant : {"paper", "exact"}
        See the module docstring.
    """
    v = _visits(variant)
    out = {"d": v["2.1"].lower.constant, "D": v["2.1"].upper.constant}
    for i, name in ((1, "2.2"), (2, "2.3"), (3, "2.4")):
        out[f"d{i}"] = v[name].lower.constant
        out[f"D{i}"] = v[name].upper.constant
    return out


def switching_times(variant: str = "exact") -> dict[str, float]:
    """The four crossing times of breakpoint 2 m/s [s], computed (eqs. 2.22-2.28).

    Keys as in :data:`PRINTED_SWITCHING_TIMES`. ``"exact"`` tracks both bounds from
    ``y(0) = 4`` with :func:`fuzzyship.bounds.subinterval_bounds`; ``"paper"`` finds
    where the paper's own solutions (printed d1, D1 and printed initial times) cross 2.

    Parameters
    ----------
    variant : {"paper", "exact"}
        See the module docstring.
    """
    _check_variant(variant)
    if variant == "exact":
        res = subinterval_result([4.0])
        (s_down, s_up), (t_down, t_up) = res.lower_switch_times, res.upper_switch_times
        return {"secant_down": s_down, "tangent_down": t_down, "tangent_up": t_up,
                "secant_up": s_up}
    v = _visits("paper")

    def first(sol, direction):
        return next(r for r, d in sol.crossings(2.0, 4.0) if d == direction)

    return {
        "secant_down": first(v["2.2"].lower, -1),
        "tangent_down": first(v["2.2"].upper, -1),
        "tangent_up": first(v["2.3"].upper, +1),
        "secant_up": first(v["2.3"].lower, +1),
    }


def _check_table(name):
    if name not in TABLES:
        hint = (f" (a number: write the string {str(name)!r})"
                if isinstance(name, (int, float)) and str(name) in TABLES else "")
        raise ParameterError(f"table must be {join(TABLES)}, got {name!r}{hint}")


def printed_table(name: str) -> dict[str, np.ndarray]:
    """The paper's printed Table ``name`` (acceptance data), NaN where it is blank.

    Columns are :data:`COLUMNS`, mapped by content: Table 2.4's column headed "Y3" is
    ``lower`` (see :data:`PRINTED_HEADERS`).

    Parameters
    ----------
    name : {"2.1", "2.2", "2.3", "2.4"}
        The table.
    """
    _check_table(name)
    rows = np.array(PRINTED_ROWS[name], dtype=float)
    out = {col: rows[:, i].copy() for i, col in enumerate(COLUMNS)}
    for arr in out.values():
        arr.flags.writeable = False
    return out


def table(name: str, variant: str = "paper") -> dict[str, np.ndarray]:
    """Table ``name`` ("2.1" ... "2.4") recomputed at the paper's printed times.

    Parameters
    ----------
    name : {"2.1", "2.2", "2.3", "2.4"}
    variant : {"paper", "exact"}
        See the module docstring.

    Returns
    -------
    dict of str to ndarray
        Columns :data:`COLUMNS`: ``t`` [s]; ``lower``, ``upper`` the bounding solutions
        [m/s] of the table's sub-interval, evaluated with its lines even outside the
        bound's own switching times (as the paper does, e.g. Table 2.2 at 0.328201 s);
        ``band`` eq. (1.17) [m/s]; ``estimate`` ``lower + band/2`` [m/s]; ``exact``
        eq. (2.9) [m/s]; ``beta_percent`` [%]. ``band``, ``estimate`` and
        ``beta_percent`` are NaN in the rows the paper leaves blank (the first and last
        rows of Tables 2.3 and 2.4, where a bound enters or leaves the sub-interval).
    """
    _check_table(name)
    visit = _visits(variant)[name]
    t = printed_table(name)["t"].copy()
    blank = np.isnan(printed_table(name)["band"])
    band = np.full(t.shape, np.nan)
    lin = visit.lines
    # (1.17) with the sub-interval's lines, from the earliest entry into it
    band[~blank] = lin.force_band / lin.slope * -np.expm1(
        -lin.slope * (t[~blank] - visit.band_t0))
    lower = np.asarray(visit.lower(t), dtype=float)
    estimate = lower + band / 2
    out = {
        "t": t,
        "lower": lower,
        "upper": np.asarray(visit.upper(t), dtype=float),
        "band": band,
        "estimate": estimate,
        "exact": exact_solution(t),
        "beta_percent": band / 2 / estimate * 100.0,
    }
    for arr in out.values():
        arr.flags.writeable = False
    return out


# -- comparison with the printed numbers ----------------------------------------------


def reproduces(computed: float, printed: float, decimals: int, *, truncated: bool = False) -> bool:
    """True if ``computed`` shows as ``printed`` at ``decimals`` decimals.

    Rounded columns allow half a unit of the last printed digit; truncated ones (β)
    allow ``0 <= computed - printed < one unit``. A tiny slack (1e-9 of a unit) absorbs
    binary round-off of the typed-in decimal numbers.

    Parameters
    ----------
    computed, printed : float
        The two values, in the same unit ([m/s], [s] or [%], as the column).
    decimals : int
        Decimals printed.
    truncated : bool
        The printed value was truncated rather than rounded.
    """
    unit = 10.0 ** -decimals
    slack = 1e-9 * unit
    if truncated:
        return -slack <= computed - printed < unit + slack
    return abs(computed - printed) <= 0.5 * unit + slack


@dataclass(frozen=True)
class Disagreement:
    """A printed number the paper's formulas do not reproduce to its printed digits.

    Attributes
    ----------
    table : str
        "2.1"-"2.4" for table cells, or an equation such as "eq. 2.24" for constants
        and switching times.
    column : str
        One of :data:`COLUMNS` for a table cell, else the constant's or switching
        time's name.
    t : float
        The row's time [s]; NaN for constants and switching times.
    printed : float
        The paper's value, in the column's unit ([m/s], [s] or [%]).
    computed : float
        The value with ``variant="paper"``, in the same unit [m/s], [s] or [%].
    reason : str
        Why the two differ.
    """

    table: str
    column: str
    t: float
    printed: float
    computed: float
    reason: str


def mismatches(variant: str = "paper") -> list[tuple[str, str, float, float, float]]:
    """Every printed table cell, constant and switching time not reproduced to its digits.

    Parameters
    ----------
    variant : {"paper", "exact"}
        See the module docstring.

    Returns
    -------
    list of (str, str, float, float, float)
        ``(table, column, t, printed, computed)`` tuples, as the fields of
        :class:`Disagreement`; compare with :data:`DISAGREEMENTS`.
    """
    out = []
    for name in TABLES:
        comp, pr = table(name, variant), printed_table(name)
        for col, dec in DECIMALS.items():
            for i, t in enumerate(pr["t"]):
                p, c = pr[col][i], comp[col][i]
                if math.isnan(p):
                    continue
                if not reproduces(c, p, dec, truncated=col == "beta_percent"):
                    out.append((name, col, float(t), float(p), float(c)))
    const = integration_constants(variant)
    for key, p in PRINTED_CONSTANTS.items():
        if not reproduces(const[key], p, CONSTANT_DECIMALS[key]):
            out.append((_CONSTANT_EQ[key], key, math.nan, p, const[key]))
    times = switching_times(variant)
    for key, p in PRINTED_SWITCHING_TIMES.items():
        if not reproduces(times[key], p, 6):
            out.append((_TIME_EQ[key], key, math.nan, p, times[key]))
    return out


_CONSTANT_EQ = {"d": "eq. 2.7", "D": "eq. 2.8", "d1": "eq. 2.15", "D1": "eq. 2.16",
                "d2": "eq. 2.23", "D2": "eq. 2.24", "d3": "eq. 2.27", "D3": "eq. 2.28"}
_TIME_EQ = {"secant_down": "eq. 2.22", "tangent_down": "eq. 2.24", "tangent_up": "eq. 2.28",
            "secant_up": "eq. 2.27"}

_WRONG_D = ("Y is eq. (2.8) evaluated with D = 2.524 instead of the printed (and correct) "
            "D = 2.534: printed - computed = -0.01 exp(-5t) in every row; y, 2Δ, yśr and β "
            "do not depend on Y and agree.")
_YD_OFF = ("eq. (2.9) (scipy.special.erf, checked against solve_ivp to 1e-9) gives the "
           "computed value; printed - computed = {diff:+.1e}, more than the rounding. Not "
           "explained; the same printed value appears in Tables {tables}.")
_YD_02 = _YD_OFF.format(diff=3.67e-5, tables="2.1 and 2.2")
_YD_05 = _YD_OFF.format(diff=3.30e-5, tables="2.1 and 2.3")
_YD_TYPO = ("eq. (2.9) gives 1.369051; the printed 1.36900 looks like 1.36905 with a digit "
            "lost. The same printed value appears in Tables 2.1 and 2.3.")
_YD_LAST = ("eq. (2.9) gives 1.4242053, i.e. 1.42421; the printed 1.42420 is 5.3e-6 low "
            "(last digit). The same printed value appears in Tables 2.1 and 2.3.")
_ROW_EARLY = ("the row was evaluated about 2e-7 s before the printed 0.269766 s: at "
              "t = 0.2697658 s the same formula gives y1 = 2.0000006, Y1 = 2.1336510 and "
              "Y2 = 2.1766892, which round to every printed value of this row.")
_Y2_START = ("y2 starts from y2(0.269766) = 2 exactly (eq. 2.22); the printed 2.000001 is "
             "y1's value copied from Table 2.2 (see that row).")
_T_TANGENT = ("the paper's own Y1 (D1 = 2.3241) is 2.000014 at the printed time (Table 2.2 "
              "prints it) and reaches 2 only at 0.3282086 s, so the printed time is 7.6e-6 s "
              "early (the text says 0.3282). With exact constants the crossing is "
              "0.3282067 s, within 1e-5 s of the printed value.")
_T_SECANT = ("the paper's own y2 is 2.000004 at the printed time (Table 2.3 prints it) and "
             "reaches 2 at 2.0129058 s, 4.2e-6 s earlier; exact constants give the same "
             "2.0129058 s.")

#: Every printed number the paper's formulas (``variant="paper"``) do not reproduce
#: to its printed digits. Checked against :func:`mismatches` by the test suite and
#: rendered into ``docs/paper.md`` by :func:`disagreement_markdown`.
DISAGREEMENTS: tuple[Disagreement, ...] = (
    Disagreement("2.1", "upper", 0.10, 2.990883, 2.99694869, _WRONG_D),
    Disagreement("2.1", "upper", 0.20, 2.386528, 2.39020650, _WRONG_D),
    Disagreement("2.1", "upper", 0.35, 1.901105, 1.90284317, _WRONG_D),
    Disagreement("2.1", "upper", 0.50, 1.683183, 1.68400339, _WRONG_D),
    Disagreement("2.1", "upper", 0.65, 1.596366, 1.59675384, _WRONG_D),
    Disagreement("2.1", "upper", 0.80, 1.576229, 1.57641183, _WRONG_D),
    Disagreement("2.1", "upper", 1.00, 1.603007, 1.60307396, _WRONG_D),
    Disagreement("2.1", "upper", 1.20, 1.664256, 1.66428116, _WRONG_D),
    Disagreement("2.1", "upper", 1.50, 1.797396, 1.79740152, _WRONG_D),
    Disagreement("2.1", "exact", 0.20, 2.34770, 2.34766326, _YD_02),
    Disagreement("2.1", "exact", 0.50, 1.59496, 1.59492701, _YD_05),
    Disagreement("2.1", "exact", 1.00, 1.36900, 1.36905150, _YD_TYPO),
    Disagreement("2.1", "exact", 1.20, 1.42420, 1.42420528, _YD_LAST),
    Disagreement("2.2", "lower", 0.269766, 2.000001, 2.00000002, _ROW_EARLY),
    Disagreement("2.2", "upper", 0.269766, 2.133651, 2.13365045, _ROW_EARLY),
    Disagreement("2.2", "exact", 0.20, 2.34770, 2.34766326, _YD_02),
    Disagreement("2.3", "lower", 0.269766, 2.000001, 2.00000000, _Y2_START),
    Disagreement("2.3", "exact", 0.50, 1.59496, 1.59492701, _YD_05),
    Disagreement("2.3", "exact", 1.00, 1.36900, 1.36905150, _YD_TYPO),
    Disagreement("2.3", "exact", 1.20, 1.42420, 1.42420528, _YD_LAST),
    Disagreement("eq. 2.24", "tangent_down", math.nan, 0.328201, 0.32820856, _T_TANGENT),
    Disagreement("eq. 2.27", "secant_up", math.nan, 2.012910, 2.01290583, _T_SECANT),
)


# -- reporting ------------------------------------------------------------------------


def _fmt(x: float, decimals: int = 6) -> str:
    return "-" if math.isnan(x) else f"{x:.{decimals}f}"


def disagreement_markdown() -> str:
    """:data:`DISAGREEMENTS` as a markdown table (the one in ``docs/paper.md``)."""
    lines = [
        "| where | column | t [s] | printed | computed | computed - printed | reason |",
        "|---|---|---|---|---|---|---|",
    ]
    for d in DISAGREEMENTS:
        where = f"Table {d.table}" if d.table in TABLES else d.table
        col = PRINTED_HEADERS[d.table][d.column] + f" (`{d.column}`)" if d.table in TABLES \
            else f"`{d.column}`"
        t = "" if math.isnan(d.t) else f"{d.t:g}"
        dec = DECIMALS.get(d.column, 6) if d.table in TABLES else 6
        lines.append(
            f"| {where} | {col} | {t} | {d.printed:.{dec}f} | {d.computed:.7f} | "
            f"{d.computed - d.printed:+.2e} | {d.reason} |"
        )
    return "\n".join(lines) + "\n"


def deviation_markdown(variant: str = "exact") -> str:
    """Largest |computed - printed| per table column, as a markdown table.

    Parameters
    ----------
    variant : {"paper", "exact"}
        See the module docstring.
    """
    lines = ["| table | " + " | ".join(f"`{c}`" for c in COLUMNS[1:]) + " |",
             "|---|" + "---|" * (len(COLUMNS) - 1)]
    listed = {(d.table, d.column, d.t) for d in DISAGREEMENTS}
    for name in TABLES:
        comp, pr = table(name, variant), printed_table(name)
        cells = []
        for col in COLUMNS[1:]:
            keep = ~np.isnan(pr[col]) & np.array(
                [(name, col, float(t)) not in listed for t in pr["t"]])
            diff = np.abs(comp[col][keep] - pr[col][keep])
            cells.append(f"{diff.max():.1e}" if diff.size else "-")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def format_table(name: str, variant: str = "paper") -> str:
    """Table ``name`` as text: the printed values, with ``[computed]`` where they differ.

    Parameters
    ----------
    name : {"2.1", "2.2", "2.3", "2.4"}
        The table.
    variant : {"paper", "exact"}
        See the module docstring.
    """
    comp, pr = table(name, variant), printed_table(name)
    heads = PRINTED_HEADERS[name]
    rows = [["t [s]"] + [heads[c] for c in COLUMNS[1:]]]
    for i, t in enumerate(pr["t"]):
        row = [np.format_float_positional(t, trim="-")]
        for col in COLUMNS[1:]:
            dec = DECIMALS[col]
            p, c = pr[col][i], comp[col][i]
            cell = _fmt(p, dec)
            if not math.isnan(p) and not reproduces(c, p, dec, truncated=col == "beta_percent"):
                cell += f" [{c:.{dec}f}]"
            row.append(cell)
        rows.append(row)
    widths = [max(len(r[j]) for r in rows) + 2 for j in range(len(rows[0]))]
    title = f"Table {name}" + (" (its headers Y3 and y3 are printed swapped)"
                               if name == "2.4" else "")
    return "\n".join([title] + ["".join(c.rjust(w) for c, w in zip(r, widths, strict=True))
                                for r in rows])


def report(variant: str = "paper") -> str:
    """Tables 2.1-2.4, constants, switching times and range exits as text.

    What ``fuzzyship paper`` prints; the figures are :func:`fuzzyship.plot.paper_figures`.
    Nothing is printed or written here.

    Parameters
    ----------
    variant : {"paper", "exact"}
        Which evaluation to show next to the printed values.

    Returns
    -------
    str
        Lines separated by newlines, without a trailing newline.
    """
    _check_variant(variant)
    lines = ["Mielewczyk (2013), example 1: dy/dt + y^2 = t^2 + 1, y(0) = 4, 1 <= y <= 4",
             f"printed values; [computed with variant={variant!r}] where they differ", ""]
    for name in TABLES:
        lines += [format_table(name, variant), ""]
    const = integration_constants(variant)
    lines.append("constants: " + ", ".join(
        f"{k} = {const[k]:.{CONSTANT_DECIMALS[k] + 2}f} (printed {v!r})"
        for k, v in PRINTED_CONSTANTS.items()))
    times = switching_times("exact")
    lines.append("switching times (exact, computed): " + ", ".join(
        f"{k} {times[k]:.7f} s (printed {v!r})" for k, v in PRINTED_SWITCHING_TIMES.items()))
    grid = np.linspace(0.0, 4.0, 801)
    one, sub = single_range_bounds(grid), subinterval_result(grid)
    one_exit, sub_exit = (next(e.time for e in r.exits if e.trajectory == "upper")
                          for r in (one, sub))
    lines.append(f"range exits: Y leaves [1, 4] at {one_exit:.4f} s (single range) and "
                 f"{sub_exit:.4f} s (sub-intervals); the paper evaluates past them.")
    lines.append(f"{len(DISAGREEMENTS)} printed numbers disagree; see "
                 "fuzzyship.paper.DISAGREEMENTS.")
    return "\n".join(lines)
