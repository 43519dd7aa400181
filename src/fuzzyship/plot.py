"""Every matplotlib call of fuzzyship.

Each ``plot_*`` function takes ``ax=None`` (then draws on the current axes of
:mod:`matplotlib.pyplot`), draws, and returns a dict of the artists it made, so callers
can restyle them. :func:`new_figure`, :func:`save_figure` and
:func:`save_simulation_figure` write files without a GUI backend (they use
:class:`matplotlib.figure.Figure` directly, never pyplot).

No other module of fuzzyship imports matplotlib; result objects reach this module
through lazy ``.plot()`` methods (:meth:`SimulationResult.plot
<fuzzyship.simulate.SimulationResult.plot>`, :meth:`MonteCarloResult.plot
<fuzzyship.montecarlo.MonteCarloResult.plot>`, :meth:`TuneReport.plot
<fuzzyship.tune.TuneReport.plot>`, :meth:`BoundsResult.plot
<fuzzyship.bounds.BoundsResult.plot>`), or are handed to it (a
:class:`~fuzzyship.fit.TrialFit` to :func:`trial_fit_figure`).
"""

from __future__ import annotations

import weakref
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.transforms import Bbox

from .curves import as_curve
from .errors import ParameterError
from .linearize import linearize
from .partition import partition, reach, uniform_partition

__all__ = [
    "REGIME_COLORS",
    "new_figure",
    "save_figure",
    "regime_color",
    "plot_linearization",
    "plot_bounds",
    "plot_memberships",
    "plot_resistance",
    "unit_spec",
    "plot_simulation",
    "plot_inputs",
    "plot_episode",
    "episode_frame",
    "EpisodeRenderer",
    "save_simulation_figure",
    "paper_figures",
    "plot_final_histogram",
    "save_montecarlo_figure",
    "plot_band_vs_rules",
    "plot_tuning",
    "plot_trial_run",
    "trial_fit_figure",
    "save_trial_fit_figure",
]

#: Colours of the regimes, by their position in ``model.regimes``: the same in the
#: membership plot, the resistance plot and the regime shading of a simulation.
#: Simulations draw blue (nominal and band), black (exact) and red (domain exits).
REGIME_COLORS = ("tab:green", "tab:orange", "tab:purple", "tab:brown", "tab:pink",
                 "tab:olive", "tab:cyan", "tab:gray")


def new_figure(width: float = 6.4, height: float = 4.2, *, nrows: int = 1, ncols: int = 1,
               sharex: bool = False):
    """A figure independent of pyplot's state: ``(fig, ax)``.

    Parameters
    ----------
    width, height : float
        Figure size [in].
    nrows, ncols : int
        Panels down and across.
    sharex : bool
        Share the x-axis between the panels (more than one panel only).

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : Axes or ndarray of Axes
        One Axes for the default single panel, else the ``(nrows, ncols)`` array of
        :meth:`matplotlib.figure.Figure.subplots` (squeezed).
    """
    fig = Figure(figsize=(width, height), layout="constrained")
    if nrows == 1 and ncols == 1:
        return fig, fig.add_subplot()
    return fig, fig.subplots(nrows, ncols, sharex=sharex)


def save_figure(fig, path, dpi: int = 150) -> Path:
    """Write ``fig`` to ``path`` (format from the suffix) and return the path.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure to write.
    path : str or Path
        Output file; the format follows the suffix.
    dpi : int
        Resolution of the written image [dots per inch].

    Returns
    -------
    Path
    """
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    return path


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.gca()
    elif not isinstance(ax, Axes):
        raise ParameterError(f"ax must be a matplotlib Axes or None, got {ax!r}")
    return ax


def _pyplot_panels(count: int) -> list:
    """``count`` stacked Axes of the current pyplot figure: its own when it has that
    many (a notebook cell drawing again), else new ones sharing the x-axis."""
    import matplotlib.pyplot as plt

    fig = plt.gcf()
    if len(fig.axes) != count:
        fig.clear()
        fig.subplots(count, 1, sharex=True)
    return list(fig.axes)


def regime_color(index: int) -> str:
    """Colour of a regime; see :data:`REGIME_COLORS`.

    Parameters
    ----------
    index : int
        The regime's position in ``model.regimes``; colours repeat cyclically.

    Returns
    -------
    str
    """
    return REGIME_COLORS[index % len(REGIME_COLORS)]


def _speed_grid(model, num: int) -> np.ndarray:
    """``num`` speeds over the model's range [m/s], plus every kink of the memberships
    and every rule node, so that piecewise-linear shapes are drawn exactly."""
    lo, hi = model.speed_range
    parts = [np.linspace(lo, hi, num)]
    for regime in model.regimes:
        parts.append(np.asarray(regime.membership.breakpoints, dtype=float))
    for rule in model.rules:
        parts.append(np.asarray(rule.interval, dtype=float))
        if rule.hat is not None:
            parts.append(np.asarray(rule.hat, dtype=float))
    u = np.concatenate(parts)
    return np.unique(np.clip(u[np.isfinite(u)], lo, hi))


def plot_linearization(curve, lin, ax=None, *, margin: float = 0.15, points: bool = True,
                       num: int = 400):
    """Fig. 1.1: a resistance curve with its secant Sc and parallel tangent St.

    Parameters
    ----------
    curve : ResistanceCurve or callable
        R(u) [N] of speed [m/s].
    lin : Linearization
        Its lines on ``[lin.u_a, lin.u_b]`` (:func:`fuzzyship.linearize.linearize`).
    ax : matplotlib.axes.Axes, optional
    margin : float
        Fraction [-] of the interval width drawn beyond each end.
    points : bool
        Mark A(u_a, R(u_a)), B(u_b, R(u_b)) and the touch point C(Ys, R(Ys)).
    num : int
        Samples of the curve.

    Returns
    -------
    dict
        ``curve``, ``secant``, ``tangent`` (Line2D); with ``points``, ``points`` (Line2D)
        and ``labels`` (list of Text).
    """
    curve = as_curve(curve)
    ax = _axes(ax)
    width = lin.u_b - lin.u_a
    lo, hi = lin.u_a - margin * width, lin.u_b + margin * width
    d_lo, d_hi = curve.domain
    lo, hi = max(lo, d_lo), min(hi, d_hi)
    u = np.linspace(lo, hi, num)
    art = {
        "curve": ax.plot(u, curve(u), color="k", label="R(u)")[0],
        "secant": ax.plot(u, lin.secant(u), color="C3", label="secant Sc = a u + b")[0],
        "tangent": ax.plot(u, lin.tangent(u), color="C0", label="tangent St = a u + B")[0],
    }
    if points:
        xs = np.array([lin.u_a, lin.u_b, lin.touch_point])
        ys = curve(xs)
        art["points"] = ax.plot(xs, ys, "o", color="k", ms=4, linestyle="none")[0]
        art["labels"] = [
            ax.annotate(name, (x, y), textcoords="offset points", xytext=(-10, 6))
            for name, x, y in zip("ABC", xs, ys, strict=True)
        ]
    ax.set_xlabel("speed u [m/s]")
    ax.set_ylabel("resistance R [N]")
    ax.legend(loc="upper left")
    return art


def plot_bounds(result, exact=None, ax=None, *, label: str | None = None,
                show_breakpoints: bool = True, **line_kw):
    """Fig. 2.1: bounding speeds over time, with the exact solution and sub-intervals.

    Parameters
    ----------
    result : BoundsResult
        From :mod:`fuzzyship.bounds`.
    exact : callable or array_like, optional
        Exact speed [m/s]: a function of time or values at ``result.t``.
    ax : matplotlib.axes.Axes, optional
    label : str, optional
        Appended to the legend entries, e.g. the interval.
    show_breakpoints : bool
        Draw each breakpoint of ``result.breakpoints`` as a horizontal line.
    **line_kw
        Passed to both bound lines (``linestyle``, ``linewidth``, ...).

    Returns
    -------
    dict
        ``lower``, ``upper`` (Line2D); ``exact`` if given; ``breakpoints`` (list).
    """
    ax = _axes(ax)
    t = np.asarray(result.t)
    tag = f" {label}" if label else ""
    art = {
        "lower": ax.plot(t, result.lower, color="C3", label=f"lower y (Sc){tag}", **line_kw)[0],
        "upper": ax.plot(t, result.upper, color="C0", label=f"upper Y (St){tag}", **line_kw)[0],
    }
    if exact is not None:
        values = exact(t) if callable(exact) else np.asarray(exact, dtype=float)
        if np.shape(values) != t.shape:
            raise ParameterError(
                f"exact must be a function of t or {t.shape[0]} values, got shape "
                f"{np.shape(values)}"
            )
        art["exact"] = ax.plot(t, values, color="k", label="exact yd")[0]
    art["breakpoints"] = []
    if show_breakpoints:
        art["breakpoints"] = [
            ax.axhline(p, color="0.6", linewidth=0.8, linestyle=":",
                       label="sub-interval ends" if k == 0 else None)
            for k, p in enumerate(result.breakpoints)
        ]
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("speed [m/s]")
    ax.legend(loc="best", fontsize="small")
    return art


# -- the Takagi-Sugeno model -------------------------------------------------------------


def plot_memberships(model, ax=None, *, rules: bool = True, hats: bool = False,
                     num: int = 801):
    """Regime memberships over the speed range, with each rule's linearization interval.

    Parameters
    ----------
    model : SurgeModel
    ax : matplotlib.axes.Axes, optional
    rules : bool
        Draw the linearization interval ``[u_a, u_b]`` [m/s] of every rule as a bracket
        below zero, two alternating rows per regime (neighbouring intervals overlap).
    hats : bool
        Also draw each rule's un-normalised weight ``mu_regime(u) * hat(u)`` [-] as a
        thin line.
    num : int
        Samples over the speed range (kinks and nodes are added).

    Returns
    -------
    dict
        ``memberships`` (list of Line2D, one per regime); with ``rules``, ``intervals``
        (list of LineCollection, one per regime); with ``hats``, ``hats`` (list of
        LineCollection, one per regime).
    """
    from matplotlib.collections import LineCollection

    ax = _axes(ax)
    u = _speed_grid(model, num)
    mu = model.firing_strengths(u)  # (n_regimes, len(u))
    art = {
        "memberships": [
            ax.plot(u, mu[i], color=regime_color(i), linewidth=2, label=r.name)[0]
            for i, r in enumerate(model.regimes)
        ]
    }
    if hats:
        art["hats"] = []
        for i, regime in enumerate(model.regimes):
            lines = [np.column_stack([u, rule.weight(u)])
                     for rule in model.rules if rule.regime == regime.name]
            lc = LineCollection(lines, colors=regime_color(i), linewidths=0.7, alpha=0.7,
                                label="rule weights" if i == 0 else None)
            art["hats"].append(ax.add_collection(lc))
    bottom = -0.02
    if rules:
        art["intervals"] = []
        row_height, cap = 0.055, 0.018
        for i, regime in enumerate(model.regimes):
            brackets = []
            for rule in (r for r in model.rules if r.regime == regime.name):
                y = -(0.06 + row_height * (2 * i + rule.index % 2))
                a, b = rule.interval
                brackets.append([(a, y + cap), (a, y), (b, y), (b, y + cap)])
                bottom = min(bottom, y - 0.03)
            lc = LineCollection(brackets, colors=regime_color(i), linewidths=1.4,
                                label="rule intervals" if i == 0 else None)
            art["intervals"].append(ax.add_collection(lc))
    lo, hi = model.speed_range
    ax.set_xlim(lo, hi)
    ax.set_xlabel("speed u [m/s]")
    ax.set_ylabel("membership μ [-]")
    # in rows above the curves, inside the axes: outside, a plain savefig cut it off
    entries = len(ax.get_legend_handles_labels()[1])
    columns = min(entries, 4)
    rows = -(-entries // max(columns, 1))
    ax.set_ylim(bottom, 1.08 + 0.1 * rows)
    ax.set_yticks([0.0, 0.25, 0.5, 0.75, 1.0])
    ax.legend(loc="upper center", ncols=columns, fontsize="small", frameon=False,
              borderaxespad=0.2, columnspacing=1.0, handlelength=1.5)
    return art


def plot_resistance(model, ax=None, *, deviation: bool = False, num: int = 801):
    """The resistance curve R(u), the TS nominal blend and its guaranteed bounds.

    Parameters
    ----------
    model : SurgeModel
    ax : matplotlib.axes.Axes, optional
    deviation : bool
        Plot everything minus R(u), so that the band (a few per mille of R for a real
        ship) becomes visible: ``R_nom - R`` and ``[R_lo - R, R_hi - R]`` [N].
    num : int
        Samples over the speed range (kinks and nodes are added).

    Returns
    -------
    dict
        ``band`` (PolyCollection of ``R_lo <= R <= R_hi``), ``curve`` (Line2D of R, a
        zero line with ``deviation``), ``nominal`` (Line2D).
    """
    ax = _axes(ax)
    u = _speed_grid(model, num)
    exact = model.curve(u)
    nominal = model.resistance(u)
    r_lo, r_hi = model.resistance_bounds(u)
    base = exact if deviation else 0.0
    art = {
        "band": ax.fill_between(u, r_lo - base, r_hi - base, color="tab:blue", alpha=0.25,
                                linewidth=0, label="TS bounds R_lo ... R_hi"),
        "curve": ax.plot(u, exact - base, color="k", linewidth=1.2,
                         label="R(u), the curve" + (" (zero)" if deviation else ""))[0],
        "nominal": ax.plot(u, nominal - base, color="tab:blue", linestyle="--",
                           label="TS nominal R_nom(u)")[0],
    }
    ax.set_xlim(*model.speed_range)
    ax.set_xlabel("speed u [m/s]")
    ax.set_ylabel("resistance minus R(u) [N]" if deviation else "resistance R [N]")
    ax.legend(loc="best", fontsize="small")
    return art


# -- simulations -------------------------------------------------------------------------


def _scenario(result, scenario):
    """Index and a picker of one scenario of a scalar (1-D) or batch (2-D) result."""
    nominal = np.asarray(result.nominal)
    if nominal.ndim == 1:
        if scenario not in (None, 0):
            raise ParameterError(
                f"scenario {scenario!r} does not exist: the result is a scalar run "
                "(1-D arrays), whose only scenario is 0"
            )
        return 0, (lambda a: np.asarray(a))
    n = nominal.shape[0]
    index = 0 if scenario is None else scenario
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) \
            or not 0 <= index < n:
        raise ParameterError(
            f"scenario must be an integer in 0..{n - 1} for this batch of {n} runs, "
            f"got {scenario!r}"
        )
    index = int(index)
    return index, (lambda a: np.asarray(a)[index])


def _regime_runs(model, speed):
    """``(regime index, first sample, last sample)`` of each stretch with one dominant
    regime; the regime at sample j holds on ``[t_j, t_{j+1}]``."""
    lo, hi = model.speed_range
    weights = model.regime_weights(np.clip(speed, lo, hi))
    dominant = np.argmax(weights, axis=0)
    change = np.flatnonzero(np.diff(dominant)) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [len(speed) - 1]])
    return [(int(dominant[s]), int(s), int(e)) for s, e in zip(starts, ends, strict=True)]


def unit_spec(unit, quantity: str = "speed") -> tuple[str, float]:
    """``(name, factor)`` of a display unit: ``value_shown = value_SI / factor``.

    Parameters
    ----------
    unit : None, str or (str, float)
        None for SI (m/s, N, kg); a unit name of :data:`fuzzyship.config.UNITS`
        (``'knots'``, ``'kN'``, ...), whose factor is taken from there, so that every
        conversion uses the same numbers; or an explicit ``(name, factor)``, the factor
        in [SI unit per display unit], e.g. ``('knots', 0.514444)``.
    quantity : {'speed', 'force', 'mass'}

    Returns
    -------
    tuple of (str, float)
    """
    from .config import UNITS  # the one table of unit factors

    if quantity not in UNITS:
        raise ParameterError(f"quantity must be one of {list(UNITS)}, got {quantity!r}")
    table = UNITS[quantity]
    if unit is None:
        name = next(iter(table))
        return name, table[name]
    if isinstance(unit, str):
        if unit not in table:
            raise ParameterError(f"unknown {quantity} unit {unit!r}; allowed: "
                                 f"{', '.join(table)} or a (name, factor) pair")
        return unit, float(table[unit])
    if (isinstance(unit, Sequence) and len(unit) == 2 and isinstance(unit[0], str)
            and np.isfinite(unit[1]) and float(unit[1]) > 0):
        return unit[0], float(unit[1])
    raise ParameterError(f"{quantity}_unit must be None, a unit name or a (name, factor > 0) "
                         f"pair, got {unit!r}")


def _simulation_axes(ax, deviation):
    """``[(axes, is_deviation_panel), ...]`` for :func:`plot_simulation`."""
    if ax is None:
        if deviation is not None:
            return [(_axes(None), bool(deviation))]
        top, bottom = _pyplot_panels(2)
        return [(top, False), (bottom, True)]
    if isinstance(ax, Axes):
        return [(ax, bool(deviation))]
    axes = tuple(np.ravel(np.asarray(ax, dtype=object)))
    if len(axes) != 2 or not all(isinstance(a, Axes) for a in axes):
        raise ParameterError(
            f"ax must be None, one Axes or two Axes (speeds, deviation), got {ax!r}")
    if deviation is not None:
        raise ParameterError("deviation is chosen by the axes when two are given: the first "
                             "shows the speeds, the second their deviation")
    return [(axes[0], False), (axes[1], True)]


def _one_ship(result) -> bool:
    """Whether the result's reference is the one exact ship (no interval parameters)."""
    unc = getattr(result, "uncertainty", None)
    return unc is None or unc.empty


def _reference_label(result) -> str:
    """The legend of the exact reference: the ship, or under interval parameters the one
    member it is, the ship at their midpoints."""
    return ("exact (non-linear)" if _one_ship(result)
            else "exact, mid-parameter ship (one member)")


def _simulation_panel(result, ax, index, pick, *, deviation, shade_regimes, exits, unit,
                      twin):
    """One panel of :func:`plot_simulation`; ``twin``: a deviation panel is drawn too."""
    name, factor = unit
    t = np.asarray(result.t)
    nominal, lower, upper = pick(result.nominal), pick(result.lower), pick(result.upper)
    reference = None if result.reference is None else pick(result.reference)
    model = result.model
    base = 0.0
    mine = [e for e in result.exits if e.scenario == index]
    if deviation:  # the exact speed, else the middle of the band
        base = 0.5 * (lower + upper) if reference is None else reference
        if mine:
            # held lines against an exact speed that runs on beyond the range: the
            # difference means nothing, and its scale would hide the band before
            first_exit = min(e.time for e in mine)
            exit_base = float(np.interp(first_exit, t, base))
            mine = [e for e in mine if e.time == first_exit]
            after = t > first_exit
            nominal, lower, upper, base = (np.where(after, np.nan, a) for a in
                                           (nominal, lower, upper, base))
            if reference is not None:
                reference = np.where(after, np.nan, reference)
    width = float(np.nanmax(upper - lower)) if np.any(np.isfinite(upper)) else 0.0
    top = np.nanmax(np.maximum(upper, nominal if reference is None else reference) - base)
    bottom = np.nanmin(np.minimum(lower, nominal if reference is None else reference) - base)
    span = max(float(top - bottom), 1e-300)
    # a band narrower than 1 % of the axis is a line: the legend must not promise one
    if deviation or width >= 0.01 * span:
        label = "guaranteed band [lower, upper]"
    else:
        # two short lines: a one-line legend ran off a 6.4 in figure
        label = (f"guaranteed bounds, {width / factor:.2g} {name} apart:\ntoo close to see "
                 "here" + (" (see below)" if twin else ""))
    art = {
        "band": ax.fill_between(t, (lower - base) / factor, (upper - base) / factor,
                                color="tab:blue", alpha=0.25, linewidth=0, label=label,
                                zorder=1),
        "lower": ax.plot(t, (lower - base) / factor, color="tab:blue", linewidth=0.7,
                         zorder=2)[0],
        "upper": ax.plot(t, (upper - base) / factor, color="tab:blue", linewidth=0.7,
                         zorder=2)[0],
        "nominal": ax.plot(t, (nominal - base) / factor, color="tab:blue", linewidth=1.8,
                           label="TS nominal", zorder=3)[0],
    }
    if reference is not None:
        art["reference"] = ax.plot(t, (reference - base) / factor, color="k", linestyle="--",
                                   linewidth=1.2, label=_reference_label(result), zorder=4)[0]
    art["regimes"] = []
    if shade_regimes:
        seen = set()
        for i, start, end in _regime_runs(model, pick(result.nominal)):
            art["regimes"].append(ax.axvspan(
                t[start], t[end], color=regime_color(i), alpha=0.13, linewidth=0, zorder=0,
                label=None if i in seen else f"regime: {model.regimes[i].name}"))
            seen.add(i)
    art["limits"] = []
    if deviation and mine:
        art["limits"].append(ax.axvline(mine[0].time, color="tab:red", linestyle=":",
                                        linewidth=1, label="range exit: not shown after"))
    if exits and mine:
        times = np.array([e.time for e in mine])
        speeds = np.array([e.speed for e in mine])
        if deviation:
            speeds = speeds - exit_base
        art["exits"] = ax.plot(times, speeds / factor, "x", color="tab:red", markersize=9,
                               markeredgewidth=2, linestyle="none",
                               label="left the speed range", zorder=5)[0]
        if not deviation:  # the limits are speeds, not deviations
            lo, hi = model.speed_range
            crossed = sorted({lo if e.speed < lo else hi for e in mine})
            art["limits"] = [ax.axhline(v / factor, color="tab:red", linestyle=":",
                                        linewidth=1) for v in crossed]
    ax.set_xlim(t[0], t[-1])
    ax.set_xlabel("time t [s]")
    if deviation:
        what = ("mid-band" if reference is None else "exact" if _one_ship(result)
                else "the mid-parameter ship")
        ax.set_ylabel(f"speed minus {what} [{name}]")
    else:
        ax.set_ylabel(f"speed u [{name}]")
    ax.legend(loc="best", fontsize="small")
    return art


#: Axes -> the scenarios their title names, for the titles plot_simulation set itself.
_SCENARIO_TITLES = weakref.WeakKeyDictionary()


def plot_simulation(result, ax=None, *, scenario: int | None = None,
                    shade_regimes: bool = True, exits: bool = True,
                    deviation: bool | None = None, speed_unit=None):
    """Nominal speed with its guaranteed band, the exact reference and the regimes.

    A real ship's band (centimetres per second) is invisible next to its speed (metres
    per second), so by default two panels are drawn: the speeds, and below them every
    speed minus the exact one (minus the middle of the band without a reference),
    where the band is seen at its true width.

    Parameters
    ----------
    result : SimulationResult
        From :func:`fuzzyship.simulate.simulate`, a scalar run (1-D arrays) or a batch
        (2-D arrays, one row per scenario).
    ax : None, Axes or pair of Axes
        None: the current pyplot figure gets two stacked panels (speeds, deviation),
        or one panel of the kind ``deviation`` says. One Axes: one panel (speeds, or
        the deviation with ``deviation=True``). Two Axes: speeds on the first, the
        deviation on the second.
    scenario : int, optional
        Row of a batch to draw (default 0; the title names it); a scalar run accepts
        only 0.
    shade_regimes : bool
        Shade the time axis by the dominant regime of the nominal speed (largest
        ``model.regime_weights``), in the colours of :func:`plot_memberships`.
    exits : bool
        Mark every domain exit of the scenario (``result.exits``) with a red cross and
        draw the speed-range limit it crossed.
    deviation : bool, optional
        With one panel, True draws the deviation panel alone, False (the default for a
        given Axes) the speeds alone. None (default) with ``ax=None`` draws both.
    speed_unit : None, str or (str, float)
        Unit of the speed axis (see :func:`unit_spec`), e.g. ``'knots'``, or a
        ``(name, factor)`` pair with the factor in [m/s per display unit]; default m/s.

    Returns
    -------
    dict
        The speed panel's (or the only panel's) artists: ``band`` (PolyCollection
        between lower and upper), ``lower``, ``upper``, ``nominal`` (Line2D);
        ``reference`` (Line2D) if the result has one; ``regimes`` (list of patches,
        one per stretch); ``exits`` (Line2D of markers, if any) and ``limits`` (list of
        Line2D). With two panels also ``deviation`` (the same keys for the deviation
        panel) and ``axes`` (the two Axes).

    Raises
    ------
    ParameterError
        A result of ``outputs='summary'`` or ``'final'``, which has no trajectories.
    """
    result.require_trajectories("plot_simulation")  # before a figure is made
    panels = _simulation_axes(ax, deviation)
    index, pick = _scenario(result, scenario)
    unit = unit_spec(speed_unit, "speed")
    arts = [_simulation_panel(result, a, index, pick, deviation=dev,
                              shade_regimes=shade_regimes, exits=exits, unit=unit,
                              twin=len(panels) == 2)
            for a, dev in panels]
    batch = np.ndim(result.nominal) == 2 and np.shape(result.nominal)[0] > 1
    top = panels[0][0]
    # one row of many: say which, in a title of our own (a caller's is kept; several
    # scenarios drawn on one Axes are listed)
    ours = _SCENARIO_TITLES.get(top)
    if batch and (not top.get_title() or ours is not None):
        shown = (ours or []) + [index]
        _SCENARIO_TITLES[top] = shown
        which = ", ".join(str(i) for i in shown)
        top.set_title(f"scenario{'s' if len(shown) > 1 else ''} {which} of "
                      f"{np.shape(result.nominal)[0]} (0-based)", fontsize="medium")
    if len(panels) == 1:
        return arts[0]
    (top, _), (bottom, _) = panels
    if top.get_shared_x_axes().joined(top, bottom):
        top.set_xlabel("")
    bottom.get_legend().remove()  # the same entries as above
    art = dict(arts[0])
    art["deviation"] = arts[1]
    art["axes"] = (top, bottom)
    return art


def plot_inputs(t, ax=None, *, thrust=None, shaft_speed=None, force_unit=None, rpm=None):
    """The programme that drove a simulation: net thrust and/or shaft speed over time.

    Parameters
    ----------
    t : array_like
        Times [s].
    ax : matplotlib.axes.Axes, optional
    thrust : array_like, optional
        Net thrust [N] at ``t`` (drawn in ``force_unit``).
    shaft_speed : array_like, optional
        Shaft speed [rev/s] at ``t``, drawn in rev/min (the unit a reader knows) on a
        twin y-axis when ``thrust`` is drawn too.
    force_unit : None, str or (str, float)
        Unit of the thrust axis (see :func:`unit_spec`), e.g. ``'kN'``, or a
        ``(name, factor)`` pair with the factor in [N per display unit]; default N.
    rpm : array_like, optional
        Deprecated: the shaft speed [rev/min]; pass ``shaft_speed=rpm/60`` instead.

    Returns
    -------
    dict
        ``thrust`` and/or ``shaft_speed`` (Line2D; also under ``rpm`` when given as
        ``rpm=``) and ``axes`` (the Axes of each, in that order).
    """
    from .programme import shaft_speed_argument
    from .propulsion import rev_per_s_to_rpm

    given_rpm = rpm is not None
    shaft_speed = shaft_speed_argument(shaft_speed, rpm)
    ax = _axes(ax)
    t = np.asarray(t, dtype=float)
    if thrust is None and shaft_speed is None:
        raise ParameterError("give thrust [N] or shaft_speed [rev/s] (or both) to draw")
    name, factor = unit_spec(force_unit, "force")
    art, axes = {}, []
    for key, values in (("thrust", thrust), ("rpm" if given_rpm else "shaft_speed",
                                             shaft_speed)):
        if values is not None and np.shape(values) != t.shape:
            raise ParameterError(f"{key} must have one value per time, shape {t.shape}, got "
                                 f"{np.shape(values)}")
    if thrust is not None:
        art["thrust"] = ax.plot(t, np.asarray(thrust, dtype=float) / factor, color="0.25",
                                linewidth=1.2, label="net thrust")[0]
        ax.set_ylabel(f"net thrust [{name}]")
        axes.append(ax)
    if shaft_speed is not None:
        r_ax = ax.twinx() if thrust is not None else ax
        shown = rev_per_s_to_rpm(np.asarray(shaft_speed, dtype=float))
        art["shaft_speed"] = r_ax.plot(t, shown, color="tab:red", linewidth=1.2,
                                       linestyle="-." if thrust is not None else "-",
                                       label="shaft speed")[0]
        if given_rpm:
            art["rpm"] = art["shaft_speed"]
        r_ax.set_ylabel("shaft speed [rev/min]")
        axes.append(r_ax)
    ax.set_xlim(t[0], t[-1])
    ax.set_xlabel("time t [s]")
    handles = [h for h in (art.get("thrust"), art.get("shaft_speed")) if h is not None]
    ax.legend(handles, [h.get_label() for h in handles], loc="best", fontsize="small")
    art["axes"] = tuple(axes)
    return art


def plot_episode(t, nominal, lower, upper, reference, ax=None, *, thrust=None,
                 speed_range=None):
    """An episode of :class:`fuzzyship.envs.SurgeSpeedEnv`: speeds, band and thrust.

    The band is centimetres per second wide next to speeds of metres per second, so
    below the speeds a second panel shows it about the nominal speed, at its width.

    Parameters
    ----------
    t : array_like
        Times [s] since the episode's start.
    nominal, lower, upper : array_like
        The nominal speed and its bounds [m/s] at ``t``.
    reference : array_like
        The reference speed [m/s] at ``t``.
    ax : None or sequence of Axes
        Two Axes (speeds, band), or three with ``thrust`` (speeds, band, thrust);
        None draws them stacked on the current pyplot figure.
    thrust : array_like, optional
        The net thrust [N] of each step, at the step's start (``t[:-1]``; NaN where there
        is none), drawn as steps.
    speed_range : (float, float), optional
        The model's speed range [m/s], drawn as dotted limits.

    Returns
    -------
    dict
        ``nominal``, ``band``, ``reference`` and ``deviation`` (the band about the
        nominal), ``thrust`` (if given); ``axes`` (the Axes) and ``figure``.
    """
    t, nominal, lower, upper, reference = (np.asarray(a, dtype=float) for a in
                                           (t, nominal, lower, upper, reference))
    panels = 2 if thrust is None else 3
    if ax is None:
        axes = _pyplot_panels(panels)
        fig = axes[0].figure
    else:
        axes = list(np.ravel(np.asarray(ax, dtype=object)))
        if len(axes) != panels or not all(isinstance(a, Axes) for a in axes):
            raise ParameterError(f"ax must be None or {panels} Axes, got {ax!r}")
        fig = axes[0].figure
    top, mid = axes[0], axes[1]
    arts = {"axes": axes, "figure": fig}
    arts["band"] = top.fill_between(t, lower, upper, color="tab:blue", alpha=0.3, lw=0,
                                    label="guaranteed band")
    (arts["nominal"],) = top.plot(t, nominal, color="tab:blue", label="nominal")
    (arts["reference"],) = top.plot(t, reference, color="k", ls="--", lw=1, label="reference")
    if speed_range is not None:
        for edge in speed_range:
            top.axhline(edge, color="tab:red", ls=":", lw=0.8)
    top.set_ylabel("speed [m/s]")
    top.legend(loc="best", fontsize="small")
    arts["deviation"] = mid.fill_between(t, lower - nominal, upper - nominal,
                                         color="tab:blue", alpha=0.3, lw=0)
    mid.axhline(0.0, color="tab:blue", lw=1)
    mid.set_ylabel("bounds - nominal\n[m/s]")
    if thrust is not None:
        force = np.asarray(thrust, dtype=float)[: max(t.size - 1, 0)]
        # each step's thrust held to its end: the last one drawn up to t[-1]
        held = np.append(force, force[-1:])
        (arts["thrust"],) = axes[2].step(t[:held.size], held / 1e3, where="post",
                                          color="tab:gray")
        axes[2].set_ylabel("thrust [kN]")
    axes[-1].set_xlabel("time [s]")
    return arts


def episode_frame(t, nominal, lower, upper, reference, *, thrust=None, speed_range=None,
                  dpi: int = 100) -> np.ndarray:
    """:func:`plot_episode` as an RGB image, for ``render_mode="rgb_array"``.

    Parameters
    ----------
    t : array_like
        Times [s] since the episode's start.
    nominal, lower, upper : array_like
        The nominal speed and its bounds [m/s] at ``t``.
    reference : array_like
        The reference speed [m/s] at ``t``.
    thrust : array_like, optional
        Each step's net thrust [N], as for :func:`plot_episode`.
    speed_range : (float, float), optional
        The model's speed range [m/s].
    dpi : int
        Resolution [dots per inch]: 640 x 480 pixels at 100.

    Returns
    -------
    ndarray of uint8, shape (height, width, 3)
    """
    return EpisodeRenderer(dpi=dpi)(t, nominal, lower, upper, reference, thrust=thrust,
                                    speed_range=speed_range)


class EpisodeRenderer:
    """:func:`episode_frame` for frame after frame: one figure, drawn again each time.

    A gymnasium env renders at every step under ``RecordVideo``; a new figure with a
    constrained layout per frame took twice as long as redrawing one with fixed margins,
    and new axes per frame twice as long as emptying the same ones (98-168 against
    48-72 ms a frame on the 2-core EPYC under load; the frames are the same).

    Parameters
    ----------
    dpi : int
        Resolution [dots per inch]: 640 x 480 pixels at 100.
    """

    def __init__(self, dpi: int = 100):
        self.dpi = dpi
        self._figure = self._canvas = None  # made at the first frame

    @property
    def figure(self):
        """The Figure drawn on (None before the first frame)."""
        return self._figure

    def __call__(self, t, nominal, lower, upper, reference, *, thrust=None,
                 speed_range=None) -> np.ndarray:
        """The frame, as :func:`episode_frame` takes its arguments; an RGB array of uint8,
        shape (height, width, 3)."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        if self._figure is None:
            self._figure = Figure(figsize=(6.4, 4.8), dpi=self.dpi)
            self._canvas = FigureCanvasAgg(self._figure)
            self._axes = None
        fig = self._figure
        panels = 2 if thrust is None else 3
        if self._axes is None or len(self._axes) != panels:
            fig.clear()
            self._axes = fig.subplots(panels, 1, sharex=True)
            # fixed margins that fit the labels: no layout engine to run per frame
            fig.subplots_adjust(left=0.15, right=0.97, top=0.97, bottom=0.1, hspace=0.15)
        else:
            # the same axes, emptied: new axes built their ticks anew, half a frame's
            # time; cla() kept the shared axes' last limits
            for ax in self._axes:
                for art in (*ax.lines, *ax.collections):
                    art.remove()
                if ax.get_legend() is not None:
                    ax.get_legend().remove()
                ax.relim()  # no data, and the view of a new axes, for all-NaN panels
                ax.viewLim.set_points(Bbox.unit().get_points())
                ax.autoscale()
        axes = self._axes
        plot_episode(t, nominal, lower, upper, reference, axes, thrust=thrust,
                     speed_range=speed_range)
        self._canvas.draw()
        return np.array(self._canvas.buffer_rgba())[..., :3]


def save_simulation_figure(named_results, path, *, deviation: bool = True, dpi: int = 150,
                           speed_unit=None, force_unit=None, inputs=None, **plot_kw) -> Path:
    """One PNG with a row of panels per ``(name, SimulationResult)``; returns ``path``.

    Parameters
    ----------
    named_results : sequence of (str, SimulationResult) or mapping name -> result
        The rows, top to bottom; ``name`` is the row's title.
    path : str or Path
        Output file; the format follows the suffix.
    deviation : bool
        Add a right-hand column with every speed minus the exact one (minus the middle
        of the band without a reference): at full scale a band of centimetres per
        second is invisible next to speeds of metres per second.
    dpi : int
        Resolution of the written image [dots per inch].
    speed_unit, force_unit : None, str or (str, float)
        Units of the speed and thrust axes (see :func:`unit_spec`): a unit name, or a
        ``(name, factor)`` pair with the factor in [SI unit per display unit]; default
        SI.
    inputs : sequence of mapping, optional
        One per row (or None for a row without): ``{'thrust': [N], 'shaft_speed':
        [rev/s]}`` at the result's times, drawn by :func:`plot_inputs` in a strip below
        the row (the key ``'rpm'`` [rev/min] is deprecated).
    **plot_kw
        Passed to :func:`plot_simulation` for every panel.
    """
    items = list(named_results.items()) if isinstance(named_results, Mapping) \
        else list(named_results)
    if not items:
        raise ParameterError("named_results is empty: give at least one (name, result) pair")
    for k, item in enumerate(items):
        if not (isinstance(item, Sequence) and len(item) == 2):
            raise ParameterError(
                f"named_results[{k}] must be a (name, SimulationResult) pair, got {item!r}"
            )
    if inputs is None:
        inputs = [None] * len(items)
    inputs = list(inputs)
    if len(inputs) != len(items):
        raise ParameterError(f"inputs needs one entry per result: got {len(inputs)} for "
                             f"{len(items)} results")
    columns = 2 if deviation else 1
    ratios = []
    for given in inputs:
        ratios += [3.0, 1.1] if given else [3.0]
    fig = Figure(figsize=(6.5 * columns, 0.5 + 0.97 * sum(ratios)), layout="constrained")
    grid = fig.add_gridspec(len(ratios), columns, height_ratios=ratios)
    row = 0
    for (name, result), given in zip(items, inputs, strict=True):
        left = fig.add_subplot(grid[row, 0])
        plot_simulation(result, ax=left, speed_unit=speed_unit,
                        **{**plot_kw, "deviation": False})
        left.set_title(str(name))
        if deviation:
            right = fig.add_subplot(grid[row, 1], sharex=left)
            plot_simulation(result, ax=right, speed_unit=speed_unit,
                            **{**plot_kw, "deviation": True})
            right.get_legend().remove()  # the same entries as on the left
            what = "middle of the band" if result.reference is None else "exact speed"
            right.set_title(f"{name}: minus the {what}")
        row += 1
        if given:
            strip = fig.add_subplot(grid[row, :], sharex=left)
            plot_inputs(result.t, ax=strip, thrust=given.get("thrust"),
                        shaft_speed=given.get("shaft_speed"), rpm=given.get("rpm"),
                        force_unit=force_unit)
            row += 1
    fig.suptitle(f"{items[0][1].model.name}: TS nominal speed with guaranteed bounds")
    return save_figure(fig, path, dpi=dpi)


def paper_figures(num: int = 801) -> dict[str, Figure]:
    """Figs. 1.1 and 2.1 of Mielewczyk (2013), from :mod:`fuzzyship.paper`.

    Parameters
    ----------
    num : int
        Output times of Fig. 2.1 on [0, 4] s.

    Returns
    -------
    dict of str to Figure
        ``{'fig_1_1': ..., 'fig_2_1': ...}``, independent of pyplot; write them with
        :func:`save_figure`.
    """
    from . import paper

    if isinstance(num, bool) or not isinstance(num, (int, np.integer)) or num < 2:
        raise ParameterError(f"num must be an integer >= 2, got {num!r}")
    fig1, ax = new_figure()
    plot_linearization(paper.CURVE, linearize(paper.CURVE, *paper.SPEED_RANGE), ax=ax)
    ax.set_title("Fig. 1.1: secant Sc and tangent St of R = y² on [1, 4]")
    grid = np.linspace(0.0, 4.0, int(num))
    fig2, ax = new_figure()
    plot_bounds(paper.single_range_bounds(grid), exact=paper.exact_solution, ax=ax,
                label="[1, 4]", show_breakpoints=False, linestyle="--")
    plot_bounds(paper.subinterval_result(grid), ax=ax, label="[2, 4], [1.2, 2], [2, 4]")
    ax.set_title("Fig. 2.1: exact yd, bounds on [1, 4] and on three sub-intervals")
    return {"fig_1_1": fig1, "fig_2_1": fig2}


# -- Monte Carlo -------------------------------------------------------------------------


def plot_final_histogram(result, ax=None, *, bins: int = 60, ok_only: bool = False,
                         speed_unit=None):
    """Distribution of the final speeds of a Monte Carlo run, with its bounds'.

    The nominal final speeds are a filled histogram; the lower and upper bounds' are
    step outlines on the same bins, so the spread the bounds add to the scenarios'
    spread is visible.

    Parameters
    ----------
    result : MonteCarloResult
        From :func:`fuzzyship.montecarlo.monte_carlo` (computed; ``.plot()`` computes a
        lazy one).
    ax : matplotlib.axes.Axes, optional
    bins : int
        Bins over the range of all three.
    ok_only : bool
        Only the scenarios whose bounds stayed in the speed range (``result.ok``).
    speed_unit : None, str or (str, float)
        Unit of the speed axis (see :func:`unit_spec`), e.g. ``'knots'``, or a
        ``(name, factor)`` pair with the factor in [m/s per display unit]; default m/s.

    Returns
    -------
    dict
        ``nominal``, ``lower``, ``upper`` (the patches of each histogram, as returned
        by :meth:`matplotlib.axes.Axes.hist`) and ``edges`` (the bin edges, in the
        axis's unit).
    """
    unit_name, factor = unit_spec(speed_unit, "speed")
    ax = _axes(ax)
    if isinstance(bins, bool) or not isinstance(bins, (int, np.integer)) or bins < 1:
        raise ParameterError(f"bins must be a positive integer, got {bins!r}")
    keep = np.asarray(result.ok, dtype=bool) if ok_only else slice(None)
    nominal, lower, upper = (np.asarray(a, dtype=float)[keep] / factor for a in result.final)
    finite = np.concatenate([x[np.isfinite(x)] for x in (nominal, lower, upper)])
    if finite.size == 0:
        raise ParameterError("no finite final speed to draw")
    lo, hi = float(finite.min()), float(finite.max())
    if hi <= lo:
        lo, hi = lo - 0.5, hi + 0.5
    edges = np.linspace(lo, hi, int(bins) + 1)
    count = nominal.size
    bad = int(np.count_nonzero(~np.asarray(result.ok, dtype=bool)))
    art = {"edges": edges}
    art["nominal"] = ax.hist(nominal, bins=edges, color="tab:blue", alpha=0.45,
                             label=f"TS nominal ({count:,} scenarios)")[2]
    art["lower"] = ax.hist(lower, bins=edges, histtype="step", color="tab:blue",
                           linestyle="--", linewidth=1.2, label="guaranteed lower bound")[2]
    art["upper"] = ax.hist(upper, bins=edges, histtype="step", color="navy",
                           linestyle=":", linewidth=1.4, label="guaranteed upper bound")[2]
    ax.set_xlabel(f"final speed u(t = {float(result.t[-1]):g} s) [{unit_name}]")
    ax.set_ylabel("scenarios per bin")
    title = f"{getattr(result.model, 'name', 'ship')}: final speeds"
    if bad and not ok_only:
        title += f" ({bad:,} scenarios' bounds left the speed range)"
    ax.set_title(title, fontsize="medium")
    ax.legend(loc="best", fontsize="small")
    return art


def save_montecarlo_figure(result, path, *, dpi: int = 150, **plot_kw) -> Path:
    """One PNG of :func:`plot_final_histogram`; returns ``path``.

    Parameters
    ----------
    result : MonteCarloResult
        The run, as for :func:`plot_final_histogram`.
    path : str or Path
        Output file; the format follows the suffix.
    dpi : int
        Resolution of the written image [dots per inch].
    **plot_kw
        Passed to :func:`plot_final_histogram`.

    Returns
    -------
    Path
    """
    fig, ax = new_figure(7.0, 4.2)
    plot_final_histogram(result, ax=ax, **plot_kw)
    return save_figure(fig, path, dpi=dpi)



# -- partitions --------------------------------------------------------------------------


def _worst_band(curve, points) -> float:
    pairs = zip(points[:-1], points[1:], strict=True)
    return max(linearize(curve, a, b).speed_band for a, b in pairs)


def _fits(curve, lower, upper, tolerance, count) -> bool:
    """True if ``count`` sub-intervals with bands <= ``tolerance`` cover the range."""
    p = lower
    for _ in range(count):
        try:
            p = reach(curve, p, upper, tolerance)
        except ParameterError:  # not even a tiny interval meets the tolerance
            return False
        if p >= upper:
            return True
    return False


def _minimax_band(curve, lower, upper, count, feasible, rtol=1e-3) -> float:
    """Smallest worst band [m/s] of any ``count`` sub-intervals, by bisection.

    The greedy partition is minimal for every tolerance (:mod:`fuzzyship.partition`),
    so ``count`` sub-intervals meet a tolerance exactly when the greedy one does;
    ``feasible`` is a tolerance known to be met (the uniform partition's band).
    """
    good, bad = feasible, 0.0
    while good - bad > rtol * good:
        mid = 0.5 * (good + bad)
        if _fits(curve, lower, upper, mid, count):
            good = mid
        else:
            bad = mid
    return good


def plot_band_vs_rules(curve, lower: float, upper: float, tolerances, ax=None):
    """Worst speed band against the number of sub-intervals: minimal vs uniform.

    For each tolerance the fewest sub-intervals that meet it are found, both free
    (:func:`fuzzyship.partition.partition`) and of equal width
    (:func:`~fuzzyship.partition.uniform_partition`). At each of those counts ``n`` the
    plot shows the worst band ``(b - B)/a`` (eq. 1.17) of the ``n`` equal sub-intervals
    and the smallest worst band any ``n`` sub-intervals can reach (the greedy
    partition at the tolerance found by bisection, to 1e-3 relative). Both axes are
    logarithmic; the minimal curve is never above the uniform one.

    Parameters
    ----------
    curve : ResistanceCurve or callable
        R(u) [N] of speed [m/s].
    lower, upper : float
        The speed range [m/s].
    tolerances : array_like
        Speed-band tolerances [m/s], > 0; they choose the counts shown.
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    dict
        ``minimal``, ``uniform`` (Line2D with markers, x = number of sub-intervals,
        y = worst band [m/s]).
    """
    curve = as_curve(curve)
    tol = np.asarray(tolerances, dtype=float)
    if tol.ndim != 1 or tol.size == 0 or not np.all(np.isfinite(tol) & (tol > 0)):
        raise ParameterError(
            f"tolerances must be a non-empty 1-D array of positive speeds [m/s], got {tolerances!r}"
        )
    ax = _axes(ax)
    counts = set()
    for value in tol:
        counts.add(len(partition(curve, lower, upper, value)) - 1)
        counts.add(len(uniform_partition(curve, lower, upper, value)) - 1)
    counts = np.array(sorted(counts))
    uniform = np.array([_worst_band(curve, uniform_partition(curve, lower, upper, count=int(n)))
                        for n in counts])
    minimal = np.array([_minimax_band(curve, lower, upper, int(n), band)
                        for n, band in zip(counts, uniform, strict=True)])
    art = {
        "minimal": ax.plot(counts, minimal, "o-", color="tab:blue",
                           label="best n sub-intervals (greedy partition)")[0],
        "uniform": ax.plot(counts, uniform, "s--", color="tab:orange",
                           label="n equal sub-intervals")[0],
    }
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("number of sub-intervals n [-]")
    ax.set_ylabel("worst speed band (b - B)/a [m/s]")
    ax.grid(True, which="both", linewidth=0.4, alpha=0.5)
    ax.legend(loc="best", fontsize="small")
    return art


# -- tuning ------------------------------------------------------------------------------


def _tuning_axes(ax):
    """``(membership axes, error axes)`` from None, one Axes (error on a twin) or two."""
    if ax is None:
        return tuple(_pyplot_panels(2))
    if isinstance(ax, Axes):
        return ax, ax.twinx()
    axes = tuple(np.ravel(np.asarray(ax, dtype=object)))
    if len(axes) != 2 or not all(isinstance(a, Axes) for a in axes):
        raise ParameterError(
            f"ax must be None, one Axes or two Axes (memberships, resistance error), got {ax!r}"
        )
    return axes


def plot_tuning(report, ax=None, *, num: int = 801):
    """Before/after of a tuning run: memberships and nominal resistance error.

    Parameters
    ----------
    report : TuneReport
        From :func:`fuzzyship.tune.tune`.
    ax : None, Axes or pair of Axes
        Two Axes: memberships on the first, the error ``R_nom(u) - R(u)`` [N] on the
        second. One Axes: the error goes on a twin y-axis, whose label sits right of
        the Axes (a figure without a layout engine clips it: make it with
        ``layout="constrained"`` or save it with ``bbox_inches="tight"``). None: the
        current pyplot figure gets two stacked panels.
    num : int
        Samples over the speed range.

    Returns
    -------
    dict
        ``before``, ``after`` (lists of Line2D, one per regime), ``error_before``,
        ``error_after`` (Line2D) and ``axes`` (the two Axes drawn on).
    """
    ax_mf, ax_err = _tuning_axes(ax)
    before, after = report.model_before, report.model_after
    u = np.union1d(_speed_grid(before, num), _speed_grid(after, num))
    art = {"before": [], "after": []}
    for i, (rb, ra) in enumerate(zip(before.regimes, after.regimes, strict=True)):
        art["before"].append(ax_mf.plot(u, rb.membership(u), color=regime_color(i),
                                        linestyle="--", linewidth=1.2,
                                        label=f"{rb.name}, before")[0])
        art["after"].append(ax_mf.plot(u, ra.membership(u), color=regime_color(i),
                                       linewidth=2.2, label=f"{ra.name}, after")[0])
    err_b = before.resistance(u) - before.curve(u)
    err_a = after.resistance(u) - after.curve(u)
    # the worst errors are the title's, the report's own (this grid may miss a peak)
    art["error_before"] = ax_err.plot(u, err_b, color="0.5", linestyle="--", linewidth=1.0,
                                      label="error before")[0]
    art["error_after"] = ax_err.plot(u, err_a, color="k", linewidth=1.0,
                                     label="error after")[0]
    ax_err.axhline(0.0, color="0.7", linewidth=0.6)
    ax_mf.set_xlim(*before.speed_range)
    ax_mf.set_ylabel("membership μ [-]")
    ax_err.set_ylabel("R_nom(u) - R(u) [N]")
    ax_err.set_xlabel("speed u [m/s]")
    ax_mf.set_title(f"tuning, objective {report.objective!r}: worst error "
                    f"{report.before:.4g} → {report.after:.4g} {report.unit}",
                    fontsize="medium")
    if isinstance(ax, Axes):  # twin axes: one legend for both, above the curves
        handles, labels = ax_mf.get_legend_handles_labels()
        more_handles, more_labels = ax_err.get_legend_handles_labels()
        ax_mf.set_xlabel("speed u [m/s]")
        columns = 3
        rows = -(-(len(labels) + len(more_labels)) // columns)
        ax_mf.set_ylim(-0.05, 1.05 + 0.12 * rows)
        low, high = ax_err.get_ylim()
        # the error curves below the legend's rows too
        ax_err.set_ylim(low, high + (high - low) * 0.12 * rows / 1.1)
        ax_mf.legend(handles + more_handles, labels + more_labels, loc="upper center",
                     ncols=columns, fontsize="x-small", frameon=False)
    else:
        if not ax_mf.get_shared_x_axes().joined(ax_mf, ax_err):
            ax_mf.set_xlabel("speed u [m/s]")
        ax_mf.legend(loc="best", fontsize="small", ncols=2)
        ax_err.legend(loc="best", fontsize="small")
    art["axes"] = (ax_mf, ax_err)
    return art


# -- trial fits --------------------------------------------------------------------------


def _run_label(run, index: int) -> str:
    """A short title for run ``index``: its file name without folders, or 'run i'."""
    if run.name is None:
        return f"run {index}"
    return Path(run.name).name or run.name


def _fit_summary(fit, speed_unit=None, mass_unit=None) -> str:
    """One line: the fitted law with its numbers (SI), the mass and the RMS residual."""
    (sn, s), (mn, mf) = unit_spec(speed_unit, "speed"), unit_spec(mass_unit, "mass")
    p = fit.parameters
    if fit.law == "polynomial":
        terms = " + ".join(f"{c:.4g} u|u|^{k - 1}" if k > 1 else f"{c:.4g} u"
                           for k, c in enumerate(fit.curve.coefficients, 1))
        law = f"R = {terms} N"
    else:
        law = f"R = {fit.curve.coefficient:.5g} u|u|^{fit.curve.exponent - 1:.4g} N"
    if s != 1.0:
        law += " (u in m/s)"
    mass = "fitted" if "mass" in p else "given"
    return (f"{fit.law} fit: {law}, m = {fit.mass / mf:.5g} {mn} ({mass}); RMS residual "
            f"{fit.residual / s:.3g} {sn} over {len(fit.runs)} run(s)")


def plot_trial_run(fit, run: int = 0, ax=None, *, residual_ax=None, num: int = 400,
                   speed_unit=None):
    """One run of a trial fit: measured speed as dots, the fitted model as a line.

    Parameters
    ----------
    fit : TrialFit
        From :func:`fuzzyship.fit.fit_trial`.
    run : int
        Index into ``fit.runs``.
    ax : matplotlib.axes.Axes, optional
        Where the speeds go.
    residual_ax : matplotlib.axes.Axes, optional
        If given, the residuals (measured minus fitted speed [m/s]) are drawn there.
    num : int
        Output times of the fitted line, equally spaced over the run (the sample times
        are added, so the line passes where the residuals are taken).
    speed_unit : None, str or (str, float)
        Unit of the speeds and residuals (see :func:`unit_spec`): a unit name, or a
        ``(name, factor)`` pair with the factor in [m/s per display unit]; default m/s.

    Returns
    -------
    dict
        ``measured`` (the dots), ``fitted`` (Line2D), and with ``residual_ax`` also
        ``residual`` (the dots) and ``zero`` (the zero line).
    """
    sn, s = unit_spec(speed_unit, "speed")
    ax = _axes(ax)
    if isinstance(run, bool) or not isinstance(run, (int, np.integer)) or not (
            -len(fit.runs) <= run < len(fit.runs)):
        raise ParameterError(f"run must be an index into fit.runs (0 to {len(fit.runs) - 1}), "
                             f"got {run!r}")
    if isinstance(num, bool) or not isinstance(num, (int, np.integer)) or num < 2:
        raise ParameterError(f"num must be an integer >= 2, got {num!r}")
    if residual_ax is not None and not isinstance(residual_ax, Axes):
        raise ParameterError(f"residual_ax must be a matplotlib Axes or None, got "
                             f"{residual_ax!r}")
    record = fit.runs[run]
    t = record.time
    dense = np.union1d(np.linspace(t[0], t[-1], int(num)), t)
    times = [None] * len(fit.runs)
    times[run] = dense
    fitted = fit.simulate(times)[run]
    on_samples = np.interp(t, dense, fitted)  # the sample times are in ``dense``
    rms = fit.run_residuals[run]
    art = {
        "measured": ax.plot(t, record.speed / s, ".", color="0.35", markersize=2.5,
                            label=f"measured ({t.size} samples)")[0],
        "fitted": ax.plot(dense, fitted / s, color="tab:blue", linewidth=1.6,
                          label=f"fitted model (RMS {rms / s:.3g} {sn})")[0],
    }
    ax.set_xlim(t[0], t[-1])
    ax.set_ylabel(f"speed u [{sn}]")
    ax.set_title(_run_label(record, run), fontsize="medium")
    ax.legend(loc="best", fontsize="small")
    if residual_ax is None:
        ax.set_xlabel("time t [s]")
        return art
    art["residual"] = residual_ax.plot(t, (record.speed - on_samples) / s, ".",
                                       color="tab:red", markersize=2.0)[0]
    art["zero"] = residual_ax.axhline(0.0, color="0.5", linewidth=0.8)
    residual_ax.set_xlim(t[0], t[-1])
    residual_ax.set_xlabel("time t [s]")
    residual_ax.set_ylabel(f"residual [{sn}]")
    return art


def trial_fit_figure(fit, *, columns: int | None = None, width: float = 5.2,
                     height: float = 3.6, num: int = 400, speed_unit=None,
                     mass_unit=None) -> Figure:
    """Measured against fitted speed on every run of a trial fit, with the residuals.

    Each run gets a speed panel (:func:`plot_trial_run`) above a smaller residual
    panel; the runs fill a grid of ``columns`` columns. The title gives the fitted
    law, the mass and the RMS residual.

    Parameters
    ----------
    fit : TrialFit
        From :func:`fuzzyship.fit.fit_trial`.
    columns : int, optional
        Runs per row (default: 1 for one run, else 2).
    width, height : float
        Size of one run's pair of panels [inches].
    num : int
        Points of each fitted line.
    speed_unit, mass_unit : None, str or (str, float)
        Units of the speeds and of the mass in the title (see :func:`unit_spec`; a
        file's units): a unit name, or a ``(name, factor)`` pair with the factor in [SI
        unit per display unit]; default SI. The law's coefficients stay SI.

    Returns
    -------
    matplotlib.figure.Figure
        Independent of pyplot; save it with :func:`save_figure`.
    """
    count = len(fit.runs)
    if columns is None:
        columns = 1 if count == 1 else 2
    if isinstance(columns, bool) or not isinstance(columns, (int, np.integer)) or columns < 1:
        raise ParameterError(f"columns must be an integer >= 1, got {columns!r}")
    columns = min(int(columns), count)
    rows = -(-count // columns)
    fig = Figure(figsize=(width * columns, 0.6 + height * rows), layout="constrained")
    grid = fig.add_gridspec(2 * rows, columns, height_ratios=[3, 1] * rows)
    for k in range(rows * columns):
        r, c = divmod(k, columns)
        ax = fig.add_subplot(grid[2 * r, c])
        res_ax = fig.add_subplot(grid[2 * r + 1, c], sharex=ax)
        if k >= count:
            ax.set_visible(False)
            res_ax.set_visible(False)
            continue
        plot_trial_run(fit, k, ax=ax, residual_ax=res_ax, num=num, speed_unit=speed_unit)
        ax.tick_params(labelbottom=False)
    verdict = "" if fit.success else " (NOT CONVERGED: " + fit.message + ")"
    fig.suptitle(_fit_summary(fit, speed_unit, mass_unit) + verdict, fontsize="medium")
    return fig


def save_trial_fit_figure(fit, path, *, dpi: int = 150, **figure_kw) -> Path:
    """Write :func:`trial_fit_figure` to ``path`` (format from the suffix); return it.

    Parameters
    ----------
    fit : TrialFit
        The fit, as for :func:`trial_fit_figure`.
    path : str or Path
        Output file; the format follows the suffix.
    dpi : int
        Resolution of the written image [dots per inch].
    **figure_kw
        Passed to :func:`trial_fit_figure`.

    Returns
    -------
    Path
    """
    return save_figure(trial_fit_figure(fit, **figure_kw), path, dpi=dpi)
