"""The Takagi-Sugeno blend as compiled tables: the layer below :class:`SurgeModel`.

A model's three blended resistance lines (``docs/engine.md`` gives the derivation) are

    R_line(u) = sum_r mu_r(u) Q_r,line(u) / sum_r mu_r(u),

where ``mu_r`` is regime ``r``'s membership and ``Q_r,line`` is, on each cell between
two neighbouring rule nodes, the quadratic that blends the lines of the two rules
peaking at the cell's ends (their triangular weights are linear across the cell). A
:class:`BlendTable` holds these per-cell quadratics once, in *local* coordinates
``x = u - p_j`` of the cell's left node ``p_j`` (so narrow cells far from zero keep
their precision), packed into two flat arrays that compiled code reads directly:
:func:`blend_eval` is the kernel, :func:`evaluate` its vectorised public wrapper.

Line indices are the speed bound each line gives, in :data:`LINE_NAMES` order:

==== ================  ============================  ================================
 0   ``nominal``       midlines                      the nominal speed
 1   ``lower``         upper supporting lines R_hi   the lower speed bound
 2   ``upper``         lower supporting lines R_lo   the upper speed bound
==== ================  ============================  ================================

Outside the speed range the blend continues as a straight line with the slope of the
rules at that end; nothing is bounded there, and :mod:`fuzzyship.simulate` reports a
trajectory that goes there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from .membership import membership_eval

__all__ = ["LINE_NAMES", "NOMINAL", "LOWER", "UPPER", "BlendTable", "blend_eval", "evaluate"]

#: Line indices, named by the speed bound they give (see the module docstring).
NOMINAL, LOWER, UPPER = 0, 1, 2
LINE_NAMES = ("nominal", "lower", "upper")

# Layout of the packed arrays (read by blend_eval; built by BlendTable.build).
#   data[0:2]   speed range lo, hi [m/s]
#   data[2:8]   edge slopes [N s/m], line * 2 + end (0 low end, 1 high end)
#   data[8]     largest rule slope [N s/m]
#   index[0]    number of regimes R;  index[1] number of kink speeds K
#   index[2]    offset of the K sorted kink speeds in data
#   index[3 + 5 r : 8 + 5 r]  regime r: shape code, cells C, offset of its 4 membership
#               parameters, of its C + 1 nodes and of its (3 lines, C cells, 3) local
#               coefficients c0 + x (c1 + x c2) [N], x = u - node [m/s]
_HEADER = 9
_REGIME = 5


@numba.njit(cache=True)
def blend_eval(data, index, line, u):
    """``(R_line(u), dR_line/du)`` [N, N s/m] of the packed table at one speed ``u``.

    At a node or membership corner the slope is the mean of the one-sided slopes of the
    memberships (their convention) and the right-hand cell's quadratic.
    """
    lo = data[0]
    hi = data[1]
    uc = min(max(u, lo), hi)
    num = 0.0
    den = 0.0
    dnum = 0.0
    dden = 0.0
    for r in range(index[0]):
        b = 3 + _REGIME * r
        code = index[b]
        cells = index[b + 1]
        mu, dmu = membership_eval(code, data[index[b + 2]:index[b + 2] + 4], uc)
        if mu == 0.0 and dmu == 0.0:
            continue
        nodes = index[b + 3]
        # binary search for the cell j with p_j <= uc < p_{j+1}
        a = 0
        z = cells
        while z - a > 1:
            mid = (a + z) // 2
            if data[nodes + mid] <= uc:
                a = mid
            else:
                z = mid
        x = uc - data[nodes + a]
        c = index[b + 4] + (line * cells + a) * 3
        q = data[c] + x * (data[c + 1] + x * data[c + 2])
        num += mu * q
        den += mu
        dnum += dmu * q + mu * (data[c + 1] + 2.0 * x * data[c + 2])
        dden += dmu
    value = num / den
    slope = (dnum - value * dden) / den
    if u > hi:
        s = data[2 + line * 2 + 1]
        return value + s * (u - hi), s
    if u < lo:
        s = data[2 + line * 2]
        return value + s * (u - lo), s
    return value, slope


@numba.njit(cache=True)
def _blend_array(data, index, line, u, value, slope):
    for i in range(u.size):
        value[i], slope[i] = blend_eval(data, index, line[i], u[i])


@dataclass(frozen=True, eq=False)
class BlendTable:
    """The blended lines of a Takagi-Sugeno surge model, ready for compiled code.

    Build one with :meth:`build`; :class:`~fuzzyship.model.SurgeModel` does so for its
    rules. The arrays are read-only.

    Attributes
    ----------
    data, index : ndarray
        The packed float64 and int64 arrays :func:`blend_eval` reads (layout in the
        module source).
    speed_range : (float, float)
        Range [m/s] on which the lines bound R.
    kinks : ndarray
        Sorted speeds [m/s] inside the range where a line's slope may jump (rule nodes,
        membership corners): integration steps end there.
    max_slope : float
        Largest rule slope [N s/m]; the fastest rate of the model is ``max_slope / m``.
    nodes : tuple of ndarray
        Each regime's rule nodes [m/s].
    """

    data: np.ndarray
    index: np.ndarray
    speed_range: tuple[float, float]
    kinks: np.ndarray
    max_slope: float
    nodes: tuple[np.ndarray, ...]

    @classmethod
    def build(cls, speed_range, regimes, edge_slopes, kinks, max_slope) -> BlendTable:
        """Pack the per-regime rule lines into a table.

        Parameters
        ----------
        speed_range : (float, float)
            ``(lo, hi)`` [m/s].
        regimes : sequence of (Membership, nodes, node_lines)
            Per regime: its membership, its ``C + 1`` increasing nodes [m/s] and, per
            node, ``(slope, nominal, upper, lower)``: the slope [N s/m] and the three
            intercepts [N] of the rule whose weight peaks at that node (the midline and
            the upper and lower supporting lines).
        edge_slopes : array_like, shape (2,)
            Slope [N s/m] of the blend's straight continuation below and above the range.
        kinks : array_like
            Kink speeds [m/s] strictly inside the range.
        max_slope : float
            Largest rule slope [N s/m].
        """
        lo, hi = (float(x) for x in speed_range)
        kinks = np.array(kinks, dtype=float)
        head = np.zeros(_HEADER)
        head[0], head[1] = lo, hi
        head[2:8] = np.tile(np.asarray(edge_slopes, dtype=float), 3)
        head[8] = float(max_slope)
        chunks = [head, kinks]
        offset = _HEADER + kinks.size
        index = [len(regimes), kinks.size, _HEADER]
        all_nodes = []
        for membership, nodes, node_lines in regimes:
            nodes = np.array(nodes, dtype=float)
            nodes.flags.writeable = False
            all_nodes.append(nodes)
            coef = _local_coefficients(nodes, np.asarray(node_lines, dtype=float))
            cells = nodes.size - 1
            index += [membership.code, cells, offset, offset + 4, offset + 4 + nodes.size]
            chunks += [membership.param_array, nodes, coef.ravel()]
            offset += 4 + nodes.size + coef.size
        data = np.ascontiguousarray(np.concatenate(chunks))
        index = np.asarray(index, dtype=np.int64)
        for arr in (data, index, kinks):
            arr.flags.writeable = False
        return cls(data, index, (lo, hi), kinks, float(max_slope), tuple(all_nodes))


def _local_coefficients(nodes, lines) -> np.ndarray:
    """``(3 lines, C cells, 3)`` coefficients of ``c0 + x (c1 + x c2)``, ``x = u - p_j``.

    Across cell ``j`` the two hat weights are ``1 - x/h`` and ``x/h``, so the slope is
    ``a_j + da x`` and the intercept ``c_j + dc x``; their line ``a(u) u + c(u)`` with
    ``u = p_j + x`` expands to ``(a_j p_j + c_j) + (a_j + da p_j + dc) x + da x^2``.
    ``lines[i] = (slope, nominal, upper, lower)``; the output's line order is
    :data:`LINE_NAMES` (nominal, then the upper line, which gives the lower speed).
    """
    p = nodes[:-1]
    h = np.diff(nodes)
    a = lines[:-1, 0]
    da = np.diff(lines[:, 0]) / h
    coef = np.empty((3, p.size, 3))
    for out, col in ((NOMINAL, 1), (LOWER, 2), (UPPER, 3)):
        c = lines[:-1, col]
        dc = np.diff(lines[:, col]) / h
        coef[out, :, 0] = a * p + c
        coef[out, :, 1] = a + da * p + dc
        coef[out, :, 2] = da
    return coef


def evaluate(table: BlendTable, u, line: int = NOMINAL, *, slope: bool = False):
    """Blended resistance line [N] (and its slope [N s/m]) at speeds ``u`` [m/s].

    Parameters
    ----------
    table : BlendTable
    u : float or array_like
        Speeds [m/s] of any shape; no range check (beyond the range the blend
        continues straight, see the module docstring).
    line : int or array_like of int
        :data:`NOMINAL`, :data:`LOWER` or :data:`UPPER` (the speed bound it gives), or
        one per speed (broadcast against ``u``).
    slope : bool
        Also return ``dR_line/du``.

    Returns
    -------
    ndarray or (ndarray, ndarray)
        Arrays shaped like ``u``.
    """
    arr, lines = np.broadcast_arrays(np.asarray(u, dtype=float), np.asarray(line, dtype=np.int64))
    if np.any((lines < 0) | (lines > 2)):
        raise ValueError(f"line indices must be 0, 1 or 2, got {np.unique(lines).tolist()}")
    flat = np.array(arr.reshape(-1))
    value = np.empty_like(flat)
    deriv = np.empty_like(flat)
    _blend_array(table.data, table.index, np.array(lines.reshape(-1)), flat, value, deriv)
    value = value.reshape(arr.shape)
    if slope:
        return value, deriv.reshape(arr.shape)
    return value
