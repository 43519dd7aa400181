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

Lines are named, and indexed, by the speed bound they give, in :data:`LINE_NAMES`
order. This is the one home of the line names and their order: every public ``line=``
argument (:meth:`SurgeModel.derivative <fuzzyship.model.SurgeModel.derivative>`,
``step``, ``jacobian``, ``thrust_for_speed``, ``equilibrium_speed``,
:func:`fuzzyship.mpc.to_casadi` ...) goes through :func:`line_index`.

==== ===============  ============================  ============================  ===========
 0   ``nominal``      nominal lines (R at nodes)    the nominal speed             ``nominal``
 1   ``lower_bound``  upper supporting lines R_hi   the lower speed bound         ``lower``
 2   ``upper_bound``  lower supporting lines R_lo   the upper speed bound         ``upper``
==== ===============  ============================  ============================  ===========

The last column is :data:`TRAJECTORIES`, the speed each line drives in a result
(``SimulationResult.lower`` ..., ``DomainExit.trajectory``). The old line names
``'upper'`` and ``'lower'`` named the *resistance* lines (``'upper'``, more resistance,
gives the lower speed bound); they are deprecated and keep that meaning, with a
:class:`~fuzzyship.errors.DeprecatedSpellingWarning`.

Outside the speed range the blend continues as a straight line with the slope of the
rules at that end; nothing is bounded there, and :mod:`fuzzyship.simulate` reports a
trajectory that goes there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numba.extending
import numpy as np

from .errors import ParameterError, check_finite, check_positive, check_real, join, warn_deprecated
from .membership import Membership, membership_eval

__all__ = ["LINE_NAMES", "LINEAR_SHAPES", "TRAJECTORIES", "NOMINAL", "LOWER", "UPPER",
           "WIDENING", "BlendTable",
           "RegimeCells", "blend_eval", "blend_value", "evaluate", "line_index", "line_jump",
           "jump_note",
           "line_indices", "line_name"]

#: Line indices, named by the speed bound they give (see the module docstring).
NOMINAL, LOWER, UPPER = 0, 1, 2
#: The line names, in index order: the nominal line and the lines giving the lower and
#: the upper speed bound.
LINE_NAMES = ("nominal", "lower_bound", "upper_bound")
#: The speed each line drives, in index order, as results name it.
TRAJECTORIES = ("nominal", "lower", "upper")
#: The direction in which each line's speed is widened by its numerical margin, in
#: index order [-]: the nominal not at all, the lower bound down, the upper bound up.
WIDENING = (0.0, -1.0, 1.0)

_LINE_INDEX = {name: i for i, name in enumerate(LINE_NAMES)}
# the deprecated resistance-line names: (the line, what it gives) -> canonical name
_RESISTANCE_NAMES = {
    "upper": ("the upper resistance line", "the lower speed bound", "lower_bound"),
    "lower": ("the lower resistance line", "the upper speed bound", "upper_bound"),
}


def line_index(line, *, extra=()) -> int:
    """The index into :data:`LINE_NAMES` of a line name [-].

    Parameters
    ----------
    line : str
        ``'nominal'``, ``'lower_bound'`` or ``'upper_bound'``: the line by the speed
        bound it gives. The deprecated ``'upper'`` (the upper resistance line, which
        gives the lower speed bound) and ``'lower'`` keep their meaning, with a
        :class:`~fuzzyship.errors.DeprecatedSpellingWarning`.
    extra : tuple of str
        Further names the caller accepts itself (such as ``'exact'``), for the error
        message only.

    Returns
    -------
    int
        :data:`NOMINAL`, :data:`LOWER` or :data:`UPPER`.

    Raises
    ------
    ParameterError
        For any other value, listing the allowed names.
    """
    i = _LINE_INDEX.get(line) if isinstance(line, str) else None
    if i is not None:
        return i
    if isinstance(line, str) and line in _RESISTANCE_NAMES:
        what, gives, name = _RESISTANCE_NAMES[line]
        warn_deprecated(f"line={line!r} names {what}, which gives {gives}: write "
                        f"line={name!r}")
        return _LINE_INDEX[name]
    raise ParameterError(f"line must be one of {join((*LINE_NAMES, *extra))}, got {line!r}")


def line_name(line) -> str:
    """The canonical name (a :data:`LINE_NAMES` entry) of a line name, as :func:`line_index`.

    Parameters
    ----------
    line : str
        A line name, canonical or deprecated.

    Returns
    -------
    str
        ``'nominal'``, ``'lower_bound'`` or ``'upper_bound'``.
    """
    return LINE_NAMES[line_index(line)]


def line_indices(lines) -> np.ndarray:
    """Line names as int64 indices into :data:`LINE_NAMES`, elementwise [-].

    Parameters
    ----------
    lines : str or (nested) sequence of str
        Names as :func:`line_index` takes them, of any shape; a deprecated name warns
        once per call.

    Returns
    -------
    numpy.ndarray of int64
        The indices, shaped like ``lines``.

    Raises
    ------
    ParameterError
        For an unknown name, listing the allowed ones.
    """
    if isinstance(lines, str):
        return np.asarray(line_index(lines), dtype=np.int64)
    names = np.asarray(lines, dtype=object)
    out = np.empty(names.shape, dtype=np.int64)
    warned = set()
    for k, name in np.ndenumerate(names):
        i = _LINE_INDEX.get(name) if isinstance(name, str) else None
        if i is None:
            if not (isinstance(name, str) and name in _RESISTANCE_NAMES):
                raise ParameterError(
                    f"line must be one of {join(LINE_NAMES)} or an array of them, got {name!r} in "
                    f"{lines!r}")
            if name not in warned:
                warned.add(name)
                i = line_index(name)
            else:
                i = _LINE_INDEX[_RESISTANCE_NAMES[name][2]]
        out[k] = i
    return out

# Layout of the packed arrays (read by blend_eval; built by BlendTable.build).
#   data[0:2]   speed range lo, hi [m/s]
#   data[2:8]   edge slopes [N s/m], line * 2 + end (0 low end, 1 high end)
#   data[8]     largest rule slope [N s/m]
#   data[9]     1 / grid step of the piece lookup table [s/m]
#   index[0]    number of regimes R;  index[1] number of kink speeds K
#   index[2]    offset of the K sorted kink speeds in data
#   index[3]    number of rational pieces P (0: no fast path, see _pieces)
#   index[4:6]  offsets in data of the P + 1 piece edges and of the (P, 14) piece
#               coefficients; index[6:8] offset and size of the lookup table in index
#   index[8 + 5 r : 13 + 5 r]  regime r: shape code, cells C, offset of its 4 membership
#               parameters, of its C + 1 nodes and of its (3 lines, C cells, 3) local
#               coefficients c0 + x (c1 + x c2) [N], x = u - node [m/s]
_HEADER = 10
_FIRST_REGIME = 8
_REGIME = 5
_PIECE = 14  # per piece: 3 lines x 4 numerator coefficients, then 2 denominator ones
#: Membership shapes that are piecewise linear, so the blend is a cubic over a line on
#: each piece, with known kinks and slopes: the shapes whose margins can be proved.
LINEAR_SHAPES = ("trimf", "trapmf")
# largest lookup table from speed to piece; beyond it the pieces are bisected
_MAX_LUT = 200_000


@numba.njit(cache=True)
def _cell(data, start, cells, x):
    """The cell ``j`` in ``[0, cells)`` with ``e_j <= x < e_{j+1}`` (clamped at the ends)
    of the ``cells + 1`` sorted edges ``data[start:]``, by bisection."""
    a = 0
    z = cells
    while z - a > 1:
        mid = (a + z) // 2
        if data[start + mid] <= x:
            a = mid
        else:
            z = mid
    return a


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
        b = _FIRST_REGIME + _REGIME * r
        code = index[b]
        cells = index[b + 1]
        mu, dmu = membership_eval(code, data[index[b + 2]:index[b + 2] + 4], uc)
        if mu == 0.0 and dmu == 0.0:
            continue
        nodes = index[b + 3]
        a = _cell(data, nodes, cells, uc)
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
def _rational_value(data, index, line, u, hint):
    """``(R_line(u), piece)`` from the rational pieces (see :func:`blend_value`).

    ``hint`` is a piece to try first: consecutive evaluations along a trajectory mostly
    fall in the same piece, and checking it is cheaper than the lookup.
    """
    lo = data[0]
    hi = data[1]
    uc = min(max(u, lo), hi)
    pieces = index[3]
    edges = index[4]
    p = hint
    if not (0 <= p < pieces and data[edges + p] <= uc
            and (p + 1 == pieces or uc < data[edges + p + 1])):
        size = index[7]
        if size > 0:
            g = int((uc - lo) * data[9])
            g = min(max(g, 0), size - 1)
            p = index[index[6] + g]
            # a grid cell holds at most one edge: the piece is p or the next one
            if p + 1 < pieces and uc >= data[edges + p + 1]:
                p += 1
        else:
            p = _cell(data, edges, pieces, uc)
    x = uc - data[edges + p]
    c = index[5] + p * _PIECE
    n = c + 4 * line
    value = (data[n] + x * (data[n + 1] + x * (data[n + 2] + x * data[n + 3]))) / (
        data[c + 12] + x * data[c + 13])
    if u > hi:
        return value + data[2 + line * 2 + 1] * (u - hi), p
    if u < lo:
        return value + data[2 + line * 2] * (u - lo), p
    return value, p


def blend_value(data, index, line, u, hint):  # pragma: no cover - see the overload
    """``(R_line(u), piece)`` [N, -]: the engine's right-hand side.

    With piecewise-linear memberships (trimf, trapmf) the blend is, between two kinks,
    exactly a cubic over a linear polynomial (:func:`_pieces`): one lookup and two
    Horner evaluations. Otherwise it is :func:`blend_eval`. Which one is decided at run
    time, by whether the table has rational pieces, so one compiled kernel serves every
    table (each specialisation of the engine costs tens of seconds of compile on a cold
    cache). ``hint`` is the piece of the previous evaluation (any integer will do); the
    piece found is returned for the next one (0 on the general path).
    """
    raise NotImplementedError("blend_value runs inside compiled code only")


@numba.extending.overload(blend_value, jit_options={"cache": True})
def _blend_value_impl(data, index, line, u, hint):
    def impl(data, index, line, u, hint):
        if index[3] > 0:
            return _rational_value(data, index, line, u, hint)
        return _general_value(data, index, line, u), np.int64(0)

    return impl


@numba.njit(cache=True)
def _general_value(data, index, line, u):
    """:func:`blend_eval`'s value, kept a call: the kernels inline only the pieces."""
    return blend_eval(data, index, line, u)[0]


@numba.njit(cache=True)
def _blend_array(data, index, line, u, value, slope, with_slope):
    piece = 0
    for i in range(u.size):
        if with_slope:
            value[i], slope[i] = blend_eval(data, index, line[i], u[i])
        else:
            value[i], piece = blend_value(data, index, line[i], u[i], piece)


@dataclass(frozen=True, eq=False)
class RegimeCells:
    """One regime of a :class:`BlendTable`: its membership and per-cell quadratics.

    On cell ``j``, ``nodes[j] <= u <= nodes[j + 1]``, line ``k`` (:data:`LINE_NAMES`
    order) of the regime is ``c0 + x (c1 + x c2)`` [N] with ``x = u - nodes[j]`` [m/s]
    and ``(c0, c1, c2) = coefficients[k, j]``; the blend is the membership-weighted mean
    of the regimes' values (module docstring).

    Attributes
    ----------
    membership : Membership
    nodes : ndarray, shape (C + 1,)
        Rule nodes [m/s], increasing.
    coefficients : ndarray, shape (3, C, 3)
        ``c0`` [N], ``c1`` [N s/m], ``c2`` [N s^2/m^2] per line and cell.
    """

    membership: object
    nodes: np.ndarray
    coefficients: np.ndarray


@dataclass(frozen=True, eq=False)
class BlendTable:
    """The blended lines of a Takagi-Sugeno surge model, ready for compiled code.

    Build one with :meth:`build`; :class:`~fuzzyship.model.SurgeModel` does so for its
    rules. Treat the arrays as read-only (``data`` and ``index`` are not flagged so,
    which would double the compiled code).

    Attributes
    ----------
    data : ndarray
        The packed float64 array :func:`blend_eval` reads (layout in the module
        source): speeds [m/s], slopes [N s/m], coefficients [N] and membership
        parameters, each in its own unit [mixed].
    index : ndarray of int
        The packed int64 offsets and counts into ``data`` (layout in the module
        source).
    speed_range : (float, float)
        Range [m/s] on which the lines bound R.
    kinks : ndarray
        Sorted speeds [m/s] inside the range where a line's slope may jump (rule nodes,
        membership corners): integration steps end there.
    max_slope : float
        Largest rule slope [N s/m]; the fastest rate of the model is ``max_slope / m``.
    nodes : tuple of ndarray
        Each regime's rule nodes [m/s].
    cells : tuple of RegimeCells
        Each regime's membership, nodes and per-cell coefficients: the table in a form
        other back ends (:func:`fuzzyship.mpc.to_casadi`) can rebuild it from.
    edge_slopes : (float, float)
        Slope [N s/m] of the straight continuation below and above the range.
    """

    data: np.ndarray
    index: np.ndarray
    speed_range: tuple[float, float]
    kinks: np.ndarray
    max_slope: float
    nodes: tuple[np.ndarray, ...]
    cells: tuple[RegimeCells, ...] = ()
    edge_slopes: tuple[float, float] = (0.0, 0.0)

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
            intercepts [N] of the rule whose weight peaks at that node (its nominal line,
            through R at the node, and the upper and lower supporting lines).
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
        index = [len(regimes), kinks.size, _HEADER, 0, 0, 0, 0, 0]
        all_nodes, coefs = [], []
        for membership, nodes, node_lines in regimes:
            nodes = np.array(nodes, dtype=float)
            nodes.flags.writeable = False
            all_nodes.append(nodes)
            coef = _local_coefficients(nodes, np.asarray(node_lines, dtype=float))
            coefs.append(coef)
            cells = nodes.size - 1
            index += [membership.code, cells, offset, offset + 4, offset + 4 + nodes.size]
            chunks += [membership.param_array, nodes, coef.ravel()]
            offset += 4 + nodes.size + coef.size
        if all(m.shape in LINEAR_SHAPES for m, _, _ in regimes):
            edges, coef = _pieces((lo, hi), kinks, regimes, all_nodes, coefs)
            index[3:6] = [edges.size - 1, offset, offset + edges.size]
            chunks += [edges, coef.ravel()]
            step = float(np.min(np.diff(edges))) / 2.0
            size = int((hi - lo) / step) + 2
            if size <= _MAX_LUT:
                grid = lo + step * np.arange(size)
                lut = np.clip(np.searchsorted(edges, grid, side="right") - 1, 0,
                              edges.size - 2)
                index[6:8] = [len(index), size]
                index += lut.tolist()
                head[9] = 1.0 / step
        data = np.ascontiguousarray(np.concatenate(chunks))
        index = np.asarray(index, dtype=np.int64)
        # data and index stay writable (never written): compiled code is then typed for
        # the same arrays as everywhere else, instead of compiling a read-only twin
        kinks.flags.writeable = False
        for coef in coefs:
            coef.flags.writeable = False
        cells = tuple(RegimeCells(m, nodes, coef) for (m, _, _), nodes, coef
                      in zip(regimes, all_nodes, coefs, strict=True))
        return cls(data, index, (lo, hi), kinks, float(max_slope), tuple(all_nodes), cells,
                   tuple(float(x) for x in np.asarray(edge_slopes, dtype=float)))

    @classmethod
    def line(cls, slope: float, intercept: float, speed_range) -> BlendTable:
        """The degenerate blend of one rule: ``R(u) = slope*u + intercept`` for all lines.

        One regime whose membership is 1 over the whole range and one cell whose two
        rules carry the same line, so every line of the table is that straight line,
        inside the range and on its straight continuation outside. The paper's
        bounding solutions (:mod:`fuzzyship.bounds`) run through the engine on such
        tables, one sub-interval at a time.

        Parameters
        ----------
        slope : float
            ``a`` [N s/m], > 0.
        intercept : float
            ``c`` [N].
        speed_range : (float, float)
            ``(lo, hi)`` [m/s], ``lo < hi``: where the engine reports leaving.

        Returns
        -------
        BlendTable
        """
        a = check_positive("slope", slope)
        c = float(check_finite("intercept", intercept))
        ends = check_finite("speed_range", speed_range)
        if ends.shape != (2,) or not ends[0] < ends[1]:
            raise ParameterError(
                f"speed_range must be (lo, hi) [m/s] with lo < hi, got {speed_range!r}")
        lo, hi = float(ends[0]), float(ends[1])
        width = hi - lo
        everywhere = Membership("trapmf", (lo - width, lo, hi, hi + width))
        rule = (a, c, c, c)
        return cls.build((lo, hi), [(everywhere, (lo, hi), (rule, rule))], (a, a), (), a)


def _pieces(speed_range, kinks, regimes, all_nodes, coefs):
    """The blend between consecutive kinks as ``cubic(x) / linear(x)``, ``x = u - edge``.

    With piecewise-linear memberships each ``mu_r`` is linear between kinks, and each
    regime's cell quadratic ``Q_r`` too is one polynomial there, so
    ``sum_r mu_r Q_r / sum_r mu_r`` is exactly a cubic over a linear polynomial on each
    piece. Returns the ``P + 1`` edges and ``(P, 14)`` coefficients: per line the cubic's
    four (increasing powers), then the denominator's two.
    """
    lo, hi = speed_range
    edges = np.unique(np.concatenate([[lo, hi], kinks]))
    coef = np.zeros((edges.size - 1, _PIECE))
    for j, (a, b) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        w = b - a
        # inside the piece, clear of any jump at its ends; the offsets are those of the
        # rounded speeds, so a narrow piece far from zero keeps its slopes exact
        u1, u2 = a + w / 3.0, a + 2.0 * w / 3.0
        x1, x2 = u1 - a, u2 - a
        for (membership, _, _), nodes, qc in zip(regimes, all_nodes, coefs, strict=True):
            m1, m2 = (float(v) for v in membership(np.array([u1, u2])))
            # a piece a few ulps wide: constant to rounding
            beta = (m2 - m1) / (x2 - x1) if x2 > x1 else 0.0
            alpha = m1 - beta * x1
            if alpha == 0.0 and beta == 0.0:
                continue
            cell = int(np.clip(np.searchsorted(nodes, a + 0.5 * w, side="right") - 1, 0,
                               nodes.size - 2))
            shift = a - nodes[cell]
            for line in range(3):
                c0, c1, c2 = qc[line, cell]
                # the cell's quadratic about the piece's left edge
                a0 = c0 + shift * (c1 + shift * c2)
                a1 = c1 + 2.0 * c2 * shift
                a2 = c2
                k = 4 * line
                coef[j, k] += alpha * a0
                coef[j, k + 1] += alpha * a1 + beta * a0
                coef[j, k + 2] += alpha * a2 + beta * a1
                coef[j, k + 3] += beta * a2
            coef[j, 12] += alpha
            coef[j, 13] += beta
    return edges, coef


def _local_coefficients(nodes, lines) -> np.ndarray:
    """``(3 lines, C cells, 3)`` coefficients of ``c0 + x (c1 + x c2)``, ``x = u - p_j``.

    Across cell ``j`` (width ``h``) the two hat weights are ``1 - x/h`` and ``x/h``, so
    the blend of the rules' lines ``L_j`` and ``L_{j+1}`` is

        L_j(p_j + x) + (x/h) (L_{j+1} - L_j)(p_j + x)
          = y_j + (a_j + d_j/h) x + (da/h) x^2,

    with ``y_j = L_j(p_j)``, ``d_j = L_{j+1}(p_j) - L_j(p_j)`` and
    ``da = a_{j+1} - a_j``. Both lines bound R on the cell, so ``d_j`` is small, and
    every term's rounding stays of the order of ``eps |L|`` however narrow the cell
    (expanding ``a(u) u + c(u)`` instead divides the intercepts' difference by ``h``
    and cancels it against ``da p_j / h``). ``lines[i] = (slope, nominal, upper,
    lower)`` (intercepts of the resistance lines); the output's line order is
    :data:`LINE_NAMES` (nominal, then the upper resistance line, which gives the lower
    speed bound).
    """
    p = nodes[:-1]
    h = np.diff(nodes)
    a0 = lines[:-1, 0]
    a1 = lines[1:, 0]
    coef = np.empty((3, p.size, 3))
    for out, col in ((NOMINAL, 1), (LOWER, 2), (UPPER, 3)):
        c0 = lines[:-1, col]
        c1 = lines[1:, col]
        y = a0 * p + c0  # L_j at its own node
        d = (a1 - a0) * p + (c1 - c0)  # L_{j+1} - L_j at p_j
        coef[out, :, 0] = y
        coef[out, :, 1] = a0 + d / h
        coef[out, :, 2] = (a1 - a0) / h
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
    arr = check_real("u", u)
    if isinstance(line, (int, np.integer)):
        if not 0 <= line <= 2:
            raise ParameterError(f"line index must be 0, 1 or 2, got {line}")
        lines = np.full(arr.size, line, dtype=np.int64)
    else:
        arr, lines = np.broadcast_arrays(arr, np.asarray(line, dtype=np.int64))
        if np.any((lines < 0) | (lines > 2)):
            raise ValueError(f"line indices must be 0, 1 or 2, got {np.unique(lines).tolist()}")
        lines = np.array(lines.reshape(-1))
    flat = np.array(arr.reshape(-1))
    value = np.empty_like(flat)
    deriv = np.empty_like(flat)
    _blend_array(table.data, table.index, lines, flat, value, deriv,
                 bool(slope))
    value = value.reshape(arr.shape)
    if slope:
        return value, deriv.reshape(arr.shape)
    return value


def line_jump(table: BlendTable, line: int, u: float) -> float:
    """How far [N] a blended line jumps at speed ``u`` [m/s] (0 where it is continuous).

    A membership ramp of zero width makes the lines jump, and a force between the two
    sides then makes a trajectory slide along the jump, which an integrator reports as
    chattering or as running out of steps; the messages of :mod:`fuzzyship.simulate` and
    :meth:`SurgeModel.step <fuzzyship.model.SurgeModel.step>` name it with this. A jump is
    a gap that does not grow with the offset from ``u``; a steep continuous line's grows
    tenfold.

    Parameters
    ----------
    table : BlendTable
        The model's table.
    line : int
        Index into :data:`LINE_NAMES`.
    u : float
        Speed [m/s] (through the water) to look at.

    Returns
    -------
    float
        The gap [N] between the line's two sides at ``u``, or 0.
    """
    d = 1e-9 * max(1.0, abs(u))
    near, far = (evaluate(table, np.array([u - e, u + e]), line) for e in (d, 10.0 * d))
    gap, wider = abs(float(near[1] - near[0])), abs(float(far[1] - far[0]))
    if gap > 1e-9 * max(1.0, abs(float(near[0]))) and wider < 2.0 * gap:
        return gap
    return 0.0


def jump_note(table: BlendTable, line: int, u: float) -> str:
    """Why a step that stopped at speed ``u`` [m/s] (through the water) could not go on,
    when :func:`line_jump` finds a jump of the line there; "" when it does not.

    Parameters
    ----------
    table : BlendTable
        The model's table.
    line : int
        Index into :data:`LINE_NAMES`.
    u : float
        Speed [m/s] where the step stopped.

    Returns
    -------
    str
        The clause for an error message, or "".
    """
    jump = line_jump(table, line, u)
    if not jump:
        return ""
    return (f"the {LINE_NAMES[line]} resistance line jumps by {jump:.4g} N at u = {u:.6g} m/s "
            "(a membership with a ramp of zero width) and the thrust lies between its two "
            "sides, so the speed slides along it; give the memberships ramps of some width "
            "there")
