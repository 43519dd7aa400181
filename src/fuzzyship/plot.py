"""Every matplotlib call of fuzzyship.

Each ``plot_*`` function takes ``ax=None`` (then draws on the current axes of
:mod:`matplotlib.pyplot`), draws, and returns a dict of the artists it made, so callers
can restyle them. :func:`new_figure` and :func:`save_figure` write files without a
GUI backend (they use :class:`matplotlib.figure.Figure` directly).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .curves import as_curve
from .errors import ParameterError

__all__ = ["new_figure", "save_figure", "plot_linearization", "plot_bounds"]


def new_figure(width: float = 6.4, height: float = 4.2):
    """A figure with one axes, independent of pyplot's state: ``(fig, ax)``."""
    fig = Figure(figsize=(width, height), layout="constrained")
    return fig, fig.add_subplot()


def save_figure(fig, path, dpi: int = 150) -> Path:
    """Write ``fig`` to ``path`` (format from the suffix) and return the path."""
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    return path


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.gca()
    return ax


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
        Fraction of the interval width drawn beyond each end.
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
            ax.axhline(p, color="0.6", linewidth=0.8, linestyle=":") for p in result.breakpoints
        ]
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("speed [m/s]")
    ax.legend(loc="best", fontsize="small")
    return art
