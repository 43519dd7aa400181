"""Partitions of a speed range into sub-intervals whose speed band meets a tolerance.

Narrowing the interval shrinks the band ``(b - B)/a`` of eq. (1.17); the paper splits
``[1, 4]`` into sub-intervals (2.10) for that reason. :func:`partition` finds the
*fewest* sub-intervals for a tolerance, :func:`uniform_partition` the equal-width
alternative it is compared with.

Why the greedy construction is minimal
--------------------------------------
Call an interval *feasible* when its speed band is <= tolerance. For a power law (and
any curve whose band grows as an interval grows) every sub-interval of a feasible
interval is feasible. The greedy partition starts at ``lower`` and makes every
sub-interval as long as feasibility allows: ``p[k+1] = reach(p[k])``, the largest
feasible right end. Take any feasible partition ``q`` with ``q[0] = p[0]``. If
``q[k] <= p[k]`` then ``[p[k], q[k+1]]`` is a sub-interval of the feasible
``[q[k], q[k+1]]``, hence feasible, so ``q[k+1] <= reach(p[k]) = p[k+1]``. By
induction the greedy partition is never behind, so it reaches ``upper`` in no more
sub-intervals than ``q`` does. ``tests/test_partition.py`` checks this against an
exhaustive search on a grid.
"""

from __future__ import annotations

import numpy as np

from .api import callable_module
from .curves import (
    CallableResistance,
    PolynomialResistance,
    PowerLaw,
    TabulatedResistance,
    as_curve,
)
from .errors import ParameterError, check_finite, check_positive
from .linearize import linearize

__all__ = ["partition", "uniform_partition", "reach", "rule_nodes", "staggered_draft",
           "min_cell_width", "repair_nodes", "MIN_CELL_FRACTION"]

MAX_INTERVALS = 10_000

#: Smallest cell between two rule nodes, as a fraction of the regime's interval [-].
#: Narrower cells are merged (:func:`rule_nodes`) or refused (given nodes, in
#: :class:`~fuzzyship.model.SurgeModel`): a node pair closer than this carries no
#: information a tolerance could need, and costs the engine a step boundary each.
MIN_CELL_FRACTION = 1e-9


def min_cell_width(lower: float, upper: float) -> float:
    """Smallest allowed distance [m/s] between two rule nodes on an interval.

    :data:`MIN_CELL_FRACTION` of its width, and never below 64 ulps of its ends.

    Parameters
    ----------
    lower, upper : float
        The interval's ends [m/s].
    """
    ulp = 64.0 * np.spacing(max(abs(lower), abs(upper), np.finfo(float).tiny))
    return max(MIN_CELL_FRACTION * (upper - lower), float(ulp))


def _check(lower, upper, tolerance):
    lo = float(check_finite("lower", lower))
    hi = float(check_finite("upper", upper))
    if not lo < hi:
        raise ParameterError(f"lower must be < upper, got lower={lower!r}, upper={upper!r} [m/s]")
    tol = check_positive("tolerance", tolerance)
    return lo, hi, tol


def _band(curve, u_a, u_b) -> float:
    return linearize(curve, u_a, u_b).speed_band


def reach(curve, start: float, upper: float, tolerance: float) -> float:
    """Largest ``u <= upper`` with ``speed_band([start, u]) <= tolerance`` [m/s].

    Found by bisection, so it assumes the band grows with the right end (true for
    power laws); the returned end is always feasible.

    Parameters
    ----------
    curve : ResistanceCurve or callable
        Resistance R(u) [N] of speed [m/s].
    start : float
        Left end [m/s] of the sub-interval.
    upper : float
        Largest right end [m/s] allowed.
    tolerance : float
        Largest speed band [m/s] of the sub-interval.
    """
    if _band(curve, start, upper) <= tolerance:
        return upper
    good, bad = start, upper
    # bisect until the bracket is at round-off level of the speeds involved
    while bad - good > 4e-15 * max(1.0, abs(bad), abs(good)):
        mid = 0.5 * (good + bad)
        if mid <= good or mid >= bad:
            break
        if _band(curve, start, mid) <= tolerance:
            good = mid
        else:
            bad = mid
    if good <= start:
        message = f"no interval starting at {start!r} m/s meets tolerance {tolerance!r} m/s"
        bound = getattr(curve, "slope_bound", lambda a, b: None)(start, upper)
        if bound is not None:
            # the certificate's widening, not the curve, may be what does not fit
            message += (
                f"; the curve's derivative bound ({bound:.6g} N s/m on [{start!r}, "
                f"{upper!r}] m/s) widens every line by up to half that slope times the "
                "spacing of its samples (docs/ts_model.md §4): "
                + ("give derivative_bound as a callable (u_a, u_b) -> L, tight on each "
                   "interval, or a larger tolerance" if hasattr(curve, "derivative_bound")
                   else "give a larger tolerance"))
        raise ParameterError(message)
    return good


def partition(curve, lower: float, upper: float, tolerance: float) -> np.ndarray:
    """Breakpoints of the fewest sub-intervals whose speed bands are all <= tolerance.

    Parameters
    ----------
    curve : ResistanceCurve or callable
        Resistance R(u) [N] of speed [m/s].
    lower, upper : float
        The speed range [m/s], ``lower < upper``.
    tolerance : float
        Largest speed band ``(upper - lower intercept)/slope`` allowed [m/s], > 0.

    Returns
    -------
    numpy.ndarray
        Increasing breakpoints [m/s]; the first is ``lower``, the last ``upper``.
        Sub-interval ``k`` is ``[p[k], p[k+1]]``.

    Notes
    -----
    Greedy farthest reach; the module docstring proves it minimal for curves whose
    band grows with the interval.
    """
    curve = as_curve(curve)
    lo, hi, tol = _check(lower, upper, tolerance)
    points = [lo]
    while points[-1] < hi:
        if len(points) > MAX_INTERVALS:
            raise ParameterError(
                f"tolerance {tolerance!r} m/s needs more than {MAX_INTERVALS} sub-intervals "
                f"on [{lo!r}, {hi!r}] m/s; choose a larger tolerance"
            )
        points.append(reach(curve, points[-1], hi, tol))
    return np.array(points)


def uniform_partition(
    curve, lower: float, upper: float, tolerance: float | None = None, *, count: int | None = None
) -> np.ndarray:
    """Equal-width breakpoints: ``count`` sub-intervals, or the fewest that meet ``tolerance``.

    Parameters
    ----------
    curve : ResistanceCurve or callable
        Resistance R(u) [N] of speed [m/s].
    lower, upper : float
        Ends of the speed range [m/s], ``lower < upper``.
    tolerance : float, optional
        Largest speed band [m/s] of every sub-interval.
    count : int, optional
        Number of sub-intervals. Give exactly one of ``tolerance`` and ``count``.
    """
    curve = as_curve(curve)
    if (tolerance is None) == (count is None):
        raise ParameterError("give exactly one of tolerance and count")
    if count is not None:
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
            raise ParameterError(f"count must be an integer >= 1, got {count!r}")
        lo, hi, _ = _check(lower, upper, 1.0)
        return np.linspace(lo, hi, int(count) + 1)
    lo, hi, tol = _check(lower, upper, tolerance)
    for n in range(1, MAX_INTERVALS + 1):
        p = np.linspace(lo, hi, n + 1)
        if all(_band(curve, p[k], p[k + 1]) <= tol for k in range(n)):
            return p
    raise ParameterError(f"tolerance {tolerance!r} m/s needs more than {MAX_INTERVALS} intervals")


def _windows_ok(curve, p, tol):
    """Which nodes' windows ``[p[k-1], p[k+1]]`` (clipped at the ends) meet ``tol``."""
    n = len(p)
    return np.array([
        _band(curve, p[max(k - 1, 0)], p[min(k + 1, n - 1)]) <= tol for k in range(n)
    ])


def _merge_close(nodes: np.ndarray, width: float) -> np.ndarray:
    """``nodes`` without any node closer than ``width`` [m/s] to the one kept before it;
    both ends stay (an interior node too close to the upper end is the one dropped)."""
    kept = [float(nodes[0])]
    for x in nodes[1:-1]:
        if x - kept[-1] >= width:
            kept.append(float(x))
    last = float(nodes[-1])
    while len(kept) > 1 and last - kept[-1] < width:
        kept.pop()
    kept.append(last)
    return np.array(kept)


def rule_nodes(curve, lower: float, upper: float, tolerance: float, *,
               include=()) -> np.ndarray:
    """Nodes of triangular rule weights on ``[lower, upper]`` that meet ``tolerance``.

    The weight of node ``k`` is the hat ``trimf(p[k-1], p[k], p[k+1])``; its support
    ``[p[k-1], p[k+1]]`` is the rule's linearization interval, so *two* neighbouring
    cells must together meet the tolerance. Staggered greedy reach achieves that:
    ``p[k+1] = reach(p[k-1])`` with ``p[1]`` midway to ``reach(p[0])``. A range that
    meets the tolerance as a whole returns just ``[lower, upper]`` (one rule), unless
    ``include`` asks for a node inside it.

    Parameters
    ----------
    curve : ResistanceCurve or callable
        Resistance R(u) [N] of speed [m/s].
    lower, upper : float
        The regime's interval [m/s].
    tolerance : float
        Largest speed band [m/s] of a rule's window.
    include : sequence of float, optional
        Speeds [m/s] that must be nodes (those strictly inside the interval are added;
        :class:`~fuzzyship.model.SurgeModel` asks for ``0`` so that its nominal passes
        through ``R(0) = 0``).

    Notes
    -----
    No two nodes are closer than :func:`min_cell_width` (:data:`MIN_CELL_FRACTION` of
    the interval): where the construction would put them closer, the later node is
    merged into the earlier one and the windows around them are checked again.

    For curves whose band does not grow with the interval (tables with flat stretches)
    the staggered construction can leave a window over the tolerance; such windows are
    then split until every one meets it (never below the minimum width), so the result
    is always valid (though not always the fewest nodes).
    """
    curve = as_curve(curve)
    lo, hi, tol = _check(lower, upper, tolerance)
    width = min_cell_width(lo, hi)
    extra = sorted({float(x) for x in include if lo + width <= float(x) <= hi - width})
    if not extra:
        return repair_nodes(curve, staggered_draft(curve, lo, hi, tol), tol)
    # a required node starts the staggered reach on either side of it, so the windows
    # next to it are as even as at a range end (inserting it into nodes placed from
    # ``lower`` would leave lopsided windows there)
    cuts = [lo, *extra, hi]
    parts = []
    for k, (a, b) in enumerate(zip(cuts[:-1], cuts[1:], strict=True)):
        if k == 0:  # below the first required node: reach downwards from it
            mirror = _mirrored(curve, b)
            parts.append(2.0 * b - np.asarray(staggered_draft(mirror, b, 2.0 * b - a, tol)))
        else:
            parts.append(np.asarray(staggered_draft(curve, a, b, tol)))
    return repair_nodes(curve, np.concatenate(parts), tol, include=extra)


def staggered_draft(curve, lower: float, upper: float, tolerance: float, *,
                    reach_from=None) -> list[float]:
    """The staggered greedy draft of :func:`rule_nodes` on ``[lower, upper]``.

    Each node is the reach of the node two before it, so that windows
    ``[p[k-1], p[k+1]]`` just meet the tolerance. The draft still needs
    :func:`repair_nodes` (merging and the tolerance check).

    Parameters
    ----------
    curve : ResistanceCurve
        Resistance R(u) [N] of speed [m/s].
    lower, upper : float
        Interval [m/s].
    tolerance : float
        Largest speed band [m/s] of a window.
    reach_from : callable, optional
        ``reach_from(start, upper) -> float`` [m/s], a replacement for
        :func:`reach` with the same meaning (``fuzzyship.tune`` passes a memoised one).

    Returns
    -------
    list of float
        Draft nodes [m/s], from ``lower`` to ``upper``.
    """
    if reach_from is None:
        def reach_from(start, top):
            return reach(curve, start, top, tolerance)
    first = reach_from(lower, upper)
    if first >= upper:
        return [lower, upper]
    p = [lower, 0.5 * (lower + first), first]
    while p[-1] < upper:
        if len(p) > MAX_INTERVALS:
            raise ParameterError(
                f"tolerance {tolerance!r} m/s needs more than {MAX_INTERVALS} rules "
                f"on [{lower!r}, {upper!r}] m/s; choose a larger tolerance"
            )
        nxt = reach_from(p[-2], upper)
        if nxt <= p[-1]:  # the band is not monotone in the start: reach from p[-1]
            nxt = reach_from(p[-1], upper)
        p.append(nxt)
    return p


def _mirrored(curve, x: float):
    """``v -> -R(2x - v)``: R mirrored about speed ``x``, with the same speed bands
    (mirroring swaps the two supporting lines and keeps the slope)."""
    if x == 0.0 and isinstance(curve, (PowerLaw, PolynomialResistance)):
        return curve  # odd: its own mirror about 0
    if isinstance(curve, TabulatedResistance):
        return TabulatedResistance(2.0 * x - curve.speed[::-1], -curve.force[::-1])
    lo, hi = curve.domain
    return CallableResistance(lambda v: -curve(2.0 * x - np.asarray(v, dtype=float)),
                              domain=(2.0 * x - hi, 2.0 * x - lo))


def repair_nodes(curve, nodes, tolerance: float, *, include=()) -> np.ndarray:
    """Well-conditioned rule nodes from a draft: merged, completed and repaired.

    The last step of :func:`rule_nodes`, for any draft of nodes (``fuzzyship.tune``
    builds its drafts with memoised reaches). It

    1. adds every speed of ``include`` strictly inside the draft's ends (replacing
       any node closer to it than :func:`min_cell_width`);
    2. merges nodes closer than :func:`min_cell_width` to the one kept before them;
    3. splits the cells around any window ``[p[k-1], p[k+1]]`` whose speed band is
       over ``tolerance``, never below twice the minimum width, until none is.

    Parameters
    ----------
    curve : ResistanceCurve or callable
        Resistance R(u) [N] of speed [m/s].
    nodes : array_like
        Draft nodes [m/s]; its first and last are the interval's ends.
    tolerance : float
        Largest speed band [m/s] of a window.
    include : sequence of float, optional
        Speeds [m/s] that must be nodes.

    Returns
    -------
    numpy.ndarray
        Increasing nodes [m/s], no two closer than :func:`min_cell_width`.

    Raises
    ------
    ParameterError
        When no such nodes meet the tolerance.
    """
    curve = as_curve(curve)
    nodes = np.unique(check_finite("nodes", nodes))
    lo, hi, tol = _check(nodes[0], nodes[-1], tolerance)
    width = min_cell_width(lo, hi)
    fixed = np.array(sorted({float(x) for x in include if lo + width <= float(x) <= hi - width}))
    for x in fixed:  # a required node replaces any node closer to it than the minimum
        keep = (np.abs(nodes - x) >= width) | (nodes == lo) | (nodes == hi)
        nodes = np.unique(np.append(nodes[keep], x))
    nodes = _merge_fixed(nodes, width, fixed)
    for _ in range(60):  # repair: split the cells around any window over tolerance
        ok = _windows_ok(curve, nodes, tol)
        if ok.all():
            return nodes
        bad = np.flatnonzero(~ok)
        cells = {k for k in bad if k + 1 < len(nodes)} | {k - 1 for k in bad if k > 0}
        mids = [0.5 * (nodes[k] + nodes[k + 1]) for k in sorted(cells)
                if nodes[k + 1] - nodes[k] >= 2.0 * width]
        if not mids:
            break
        nodes = _merge_fixed(np.unique(np.concatenate([nodes, mids])), width, fixed)
        if len(nodes) > MAX_INTERVALS:
            break
    raise ParameterError(
        f"could not place rule nodes meeting tolerance {tolerance!r} m/s on "
        f"[{lo!r}, {hi!r}] m/s; choose a larger tolerance"
    )


def _merge_fixed(nodes, width, fixed):
    """:func:`_merge_close`, keeping every node in ``fixed``."""
    if fixed.size == 0:
        return _merge_close(nodes, width)
    # merge each stretch between fixed nodes on its own, so the fixed ones stay
    cuts = np.concatenate([[nodes[0]], np.sort(fixed), [nodes[-1]]])
    parts = [_merge_close(nodes[(nodes >= a) & (nodes <= b)], width)
             for a, b in zip(cuts[:-1], cuts[1:], strict=True)]
    return np.unique(np.concatenate(parts))


callable_module(__name__, partition)  # fs.partition(...) and fs.partition.<name> both work (api.py)
