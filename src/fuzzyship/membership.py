"""Validated membership functions over surge speed, in scikit-fuzzy's shapes.

A regime's membership ``mu(u)`` is one of the eleven shapes of
:mod:`skfuzzy.membership` (scikit-fuzzy 0.5.0), with the same parameter order and
meaning. scikit-fuzzy checks its parameters with ``assert`` (gone under ``python -O``),
returns NaN for some degenerate ones and costs ~40 us per call even on one speed, so
this module

* validates every parameter set *before* anything is evaluated, raising
  :class:`~fuzzyship.errors.ParameterError` with the shape, parameter and value;
* evaluates with one compiled (numba) kernel, :func:`membership_eval`, which returns
  ``mu`` and ``d mu/du`` at one speed with the very formulas of scikit-fuzzy
  (agreement to 1e-12 is tested; the piecewise shapes are bit for bit the same, the
  others within a few ulp), never warns, never overflows into NaN and propagates NaN.
  :meth:`Membership.__call__`, :meth:`Membership.derivative` (any array shape, through
  :func:`membership_eval_array`) and :meth:`Membership.scalar` (one float) all call it,
  and compiled callers can call it directly with :attr:`Membership.code` and
  :attr:`Membership.param_array`;
* keeps :meth:`Membership.reference`, the evaluation through scikit-fuzzy itself, for
  cross-checks.

The kernel selects the shape by an integer code (:data:`SHAPE_CODES`, the position in
the registry :data:`SHAPES`, which also holds each shape's validation and geometry);
:class:`Membership` is a thin, immutable wrapper around both. The kernel is compiled
on first use and cached on disk (numba ``cache=True``).

Boundary conventions (those of scikit-fuzzy 0.5.0)
--------------------------------------------------
* ``trimf`` and ``trapmf`` are 0 at their feet ``a`` and ``c`` (``d``) and 1 on
  ``[b, c]``. A *shoulder* (``a == b`` or ``c == d``) is legal: ``trapmf`` with
  ``(0, 0, 5, 8)`` has ``mu(0) = 1`` but ``mu(u) = 0`` for ``u < 0``; a shoulder is a
  jump, not an open end (use ``zmf``/``smf`` or put the foot outside the speed range).
* ``smf``, ``zmf`` and ``pimf`` are quadratic splines, 0.5 at the midpoints; they need
  ``a < b`` (and ``c < d``): with ``a == b`` scikit-fuzzy divides 0 by 0.
* ``sigmf``, ``dsigmf``, ``psigmf``, ``gaussmf``, ``gauss2mf`` and ``gbellmf`` are
  positive everywhere, so their support is the whole line; the sigmoid shapes never
  reach 1 (no core), although the floating-point values round to 1.0 far out.
* ``dsigmf`` is accepted only with equal slopes ``c1 == c2`` (otherwise ``f1 - f2``
  is negative somewhere). Where both sigmoids exceed 1/2, scikit-fuzzy's ``f1 - f2``
  cancels (exactly 0 once both round to 1); fuzzyship evaluates
  ``(1 - f2) - (1 - f1)`` there instead (within 4e-16 of scikit-fuzzy).

Symbols: ``u`` surge speed [m/s]; the parameters are speeds [m/s] except the sigmoid
slopes ``c`` [s/m] and the bell exponent ``b`` [-].
"""

from __future__ import annotations

import difflib
import math
import numbers
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numba
import numpy as np

from .errors import ParameterError, check_real, join

__all__ = [
    "SHAPES",
    "SHAPE_CODES",
    "PARAM_ROLES",
    "params_in_unit",
    "ShapeSpec",
    "Membership",
    "membership",
    "membership_eval",
    "membership_eval_array",
]

_INF = math.inf
_NAN = math.nan
_MIN_NORMAL = sys.float_info.min  # smallest positive normal float


# ---------------------------------------------------------------------------------
# The compiled kernel
# ---------------------------------------------------------------------------------
# One function for all shapes, selected by an integer code, so that numba compiles a
# single small function (and caches it) instead of one per shape. The codes follow
# the order of SHAPES; ShapeSpec.code and SHAPE_CODES carry them.

_TRIMF, _TRAPMF, _GAUSSMF, _GAUSS2MF, _GBELLMF = 0, 1, 2, 3, 4
_SIGMF, _DSIGMF, _PSIGMF, _PIMF, _SMF, _ZMF = 5, 6, 7, 8, 9, 10


@numba.njit(cache=True)
def membership_eval(code, p, u):
    """``(mu(u), d mu/du)`` of one shape at one speed: the compiled kernel.

    Parameters
    ----------
    code : int
        The shape, ``SHAPE_CODES[shape]`` (``Membership.code``).
    p : ndarray of float64, shape (4,)
        The parameters in scikit-fuzzy's order, padded with 0.0
        (``Membership.param_array``). They are not validated here: build a
        :class:`Membership` for that.
    u : float
        Surge speed [m/s].

    Returns
    -------
    mu : float
        Membership degree [-] in ``[0, 1]``.
    dmu_du : float
        Its derivative [1/(m/s)]. At a kink of ``trimf``/``trapmf`` the mean of the two
        one-sided slopes; a shoulder's jump adds nothing; 0 at the centre of a
        ``gbellmf``.

    Notes
    -----
    The values are scikit-fuzzy's formulas, with its choice of branch at the
    breakpoints. NaN gives ``(nan, nan)``, ``u = +-inf`` the limits, and nothing
    overflows into NaN (exponentials of ``-|z|`` only). An unknown code gives
    ``(nan, nan)``.
    """
    if u != u:  # NaN: some formulas below are comparisons only and would drop it
        return _NAN, _NAN

    if code == _TRIMF or code == _TRAPMF:
        # a triangle is a trapezoid with an empty plateau [b, b]
        a, b = p[0], p[1]
        if code == _TRIMF:
            c, d = p[1], p[2]
        else:
            c, d = p[2], p[3]
        # ramps clipped to [0, 1]; a shoulder (zero-width ramp) is a step
        if a < b:
            up = (min(max(u, a), b) - a) / (b - a)
        else:
            up = 1.0 if u >= a else 0.0
        if c < d:
            down = (d - min(max(u, c), d)) / (d - c)
        else:
            down = 1.0 if u <= d else 0.0
        # one-sided slopes; empty pieces are skipped, so a shoulder's jump adds nothing
        rise = 1.0 / (b - a) if b > a else 0.0
        fall = -1.0 / (d - c) if d > c else 0.0
        if u <= a:
            left = 0.0
        elif u <= b:
            left = rise
        elif u <= c:
            left = 0.0
        elif u <= d:
            left = fall
        else:
            left = 0.0
        if u < a:
            right = 0.0
        elif u < b:
            right = rise
        elif u < c:
            right = 0.0
        elif u < d:
            right = fall
        else:
            right = 0.0
        return min(up, down), 0.5 * (left + right)

    if code == _SMF or code == _ZMF or code == _PIMF:
        # quadratic splines on [a, b] (and falling on [c, d] for pimf), 0.5 at the
        # midpoints; clipping u keeps the formulas bounded for any u
        a, b = p[0], p[1]
        w, m = b - a, (a + b) / 2.0
        uc = min(max(u, a), b)
        ta, tb = (uc - a) / w, (uc - b) / w
        slope = (4.0 * (uc - a) if uc < m else 4.0 * (b - uc)) / (w * w)
        if code == _SMF:  # scikit-fuzzy takes the second branch at u == m
            return (2.0 * ta * ta if uc < m else 1.0 - 2.0 * tb * tb), slope
        if code == _ZMF:
            return (1.0 - 2.0 * ta * ta if uc < m else 2.0 * tb * tb), -slope
        # pimf: unlike smf, the rising half takes its first branch at u == m1
        rise = 2.0 * ta * ta if uc <= m else 1.0 - 2.0 * tb * tb
        c, d = p[2], p[3]
        w2, m2 = d - c, (c + d) / 2.0
        ur = min(max(u, c), d)
        tc, td = (ur - c) / w2, (ur - d) / w2
        fall = 1.0 - 2.0 * tc * tc if ur < m2 else 2.0 * td * td
        slope2 = (4.0 * (ur - c) if ur < m2 else 4.0 * (d - ur)) / (w2 * w2)
        # rise == 1 right of b and fall == 1 left of c; each slope is 0 outside its half
        return min(rise, fall), slope - slope2

    if code == _GAUSSMF or code == _GAUSS2MF:
        # gaussmf: (mean, sigma) = p[0:2]; gauss2mf: left Gaussian (p[0], p[1]) up to
        # mean1, 1 on [mean1, mean2], right Gaussian (p[2], p[3]) above mean2
        if code == _GAUSSMF:
            mean, sigma = p[0], p[1]
        elif u <= p[0]:
            mean, sigma = p[0], p[1]
        elif u > p[2]:
            mean, sigma = p[2], p[3]
        else:
            return 1.0, 0.0
        e = u - mean
        mu = math.exp(-(e * e) / (2.0 * (sigma * sigma)))  # e*e may be inf: exp(-inf) = 0
        # slope from a clipped u: exp(-800) == 0 already, and inf * 0 would be NaN
        ec = min(max(u, mean - 40.0 * sigma), mean + 40.0 * sigma) - mean
        dmu = -ec / (sigma * sigma) * math.exp(-(ec * ec) / (2.0 * (sigma * sigma)))
        return mu, dmu

    if code == _GBELLMF:
        a, pw, c = p[0], 2.0 * p[1], p[2]
        t = abs((u - c) / a)
        big_t = t**pw  # may overflow to inf: mu = 0
        mu = 1.0 / (1.0 + big_t)
        # d mu/du = -2b mu (1 - mu)/(u - c) with mu (1 - mu) = r/(1 + r)**2 and
        # r = min(t, 1/t)**(2b) <= 1, which never overflows (r = 0 where t**(2b) does,
        # as r < 6e-309 there); 0 at the centre (a cusp if b < 1/2)
        r = 1.0 / big_t if t > 1.0 else big_t
        den = u - c
        dmu = -pw * r / ((1.0 + r) * (1.0 + r)) / den if den != 0.0 else 0.0
        return mu, dmu

    if code == _SIGMF or code == _DSIGMF or code == _PSIGMF:
        # sigmoids s = 1/(1 + exp(-z)), z = c (u - b), from e = exp(-|z|) in [0, 1]:
        # s and its complement q = 1 - s are 1/(1 + e) and e/(1 + e), never inf/inf
        z1 = p[1] * (u - p[0])
        e1 = math.exp(-abs(z1))
        s1 = 1.0 / (1.0 + e1) if z1 >= 0.0 else e1 / (1.0 + e1)
        q1 = e1 / (1.0 + e1) if z1 >= 0.0 else 1.0 / (1.0 + e1)
        d1 = p[1] * e1 / ((1.0 + e1) * (1.0 + e1))  # c s (1 - s)
        if code == _SIGMF:
            return s1, d1
        z2 = p[3] * (u - p[2])
        e2 = math.exp(-abs(z2))
        s2 = 1.0 / (1.0 + e2) if z2 >= 0.0 else e2 / (1.0 + e2)
        q2 = e2 / (1.0 + e2) if z2 >= 0.0 else 1.0 / (1.0 + e2)
        d2 = p[3] * e2 / ((1.0 + e2) * (1.0 + e2))
        if code == _PSIGMF:
            return s1 * s2, d1 * s2 + s1 * d2
        # dsigmf, z1 > z2 (validation: c1 == c2, b1 before b2). Where both sigmoids
        # exceed 1/2, s1 - s2 cancels; (1 - s2) - (1 - s1) = q2 - q1 does not
        y = q2 - q1 if z2 > 0.0 else s1 - s2
        return max(y, 0.0), d1 - d2  # clipped at 0 against rounding: s1 > s2 exactly

    return _NAN, _NAN


@numba.njit(cache=True)
def membership_eval_array(code, p, u, mu_out, dmu_out):
    """:func:`membership_eval` over a 1-d array of speeds, written into two outputs.

    Parameters
    ----------
    code : int
        The shape, ``SHAPE_CODES[shape]``.
    p : ndarray of float64, shape (4,)
        Parameters padded with 0.0 (``Membership.param_array``).
    u : ndarray of float64, shape (n,)
        Surge speeds [m/s], C-contiguous.
    mu_out, dmu_out : ndarray of float64, shape (n,)
        Receive ``mu(u)`` [-] and ``d mu/du`` [1/(m/s)].
    """
    for i in range(u.shape[0]):
        mu_out[i], dmu_out[i] = membership_eval(code, p, u[i])


def _evaluate(code: int, p: np.ndarray, u) -> tuple[np.ndarray, np.ndarray]:
    """``(mu, d mu/du)`` at speeds ``u`` [m/s] of any shape, as float arrays of that shape."""
    x = _as_speed(u)
    flat = np.ascontiguousarray(x).reshape(-1)
    if not flat.flags.writeable:  # one array type for the kernel: no extra compilation
        flat = flat.copy()
    mu, dmu = np.empty(flat.shape), np.empty(flat.shape)
    membership_eval_array(code, p, flat, mu, dmu)
    return mu.reshape(x.shape), dmu.reshape(x.shape)


# ---------------------------------------------------------------------------------
# scikit-fuzzy itself (imported lazily: it costs ~0.4 s and is needed only here)
# ---------------------------------------------------------------------------------


def _skfuzzy(name: str, x: np.ndarray, params: tuple[float, ...]) -> np.ndarray:
    import skfuzzy.membership as skm

    f = getattr(skm, name)
    if name in ("trimf", "trapmf"):
        return f(x, list(params))
    return f(x, *params)


# ---------------------------------------------------------------------------------
# Validation of the shape-specific rules
# ---------------------------------------------------------------------------------


def _fmt(names, values) -> str:
    return f"({', '.join(names)}) = ({', '.join(repr(v) for v in values)})"


def _check_order(shape, names, p, rule, pairs):
    """``pairs`` = [(i, j, strict, note)]: p[i] <= p[j] (or <) is required."""
    for i, j, strict, note in pairs:
        if p[i] > p[j] or (strict and p[i] == p[j]):
            rel = "==" if p[i] == p[j] else ">"
            raise ParameterError(
                f"{shape} parameters {_fmt(names, p)} must satisfy {rule}, but "
                f"{names[i]} = {p[i]!r} {rel} {names[j]} = {p[j]!r}{note}"
            )


def _check_width(shape, names, p, i, j):
    """The formulas divide by p[j] - p[i]: it must be a finite float."""
    if not math.isfinite(p[j] - p[i]):
        raise ParameterError(
            f"{shape} parameters {names[i]} = {p[i]!r} and {names[j]} = {p[j]!r}: "
            f"{names[j]} - {names[i]} overflows; the span must be a finite float"
        )


def _check_midpoint(shape, names, p, i, j):
    """smf/zmf/pimf switch formulas at (p[i] + p[j])/2, which must lie strictly inside."""
    _check_width(shape, names, p, i, j)
    m = (p[i] + p[j]) / 2.0
    if not p[i] < m < p[j]:
        raise ParameterError(
            f"{shape} parameters {names[i]} = {p[i]!r} and {names[j]} = {p[j]!r} are too "
            f"close: their midpoint {m!r} is not strictly between them"
        )


def _check_positive(shape, name, value, what):
    if not value > 0.0:
        raise ParameterError(f"{shape} parameter {name} ({what}) must be > 0, got {value!r}")


def _check_sigma(shape, name, sigma):
    _check_positive(shape, name, sigma, "standard deviation")
    s2 = sigma * sigma
    if not (s2 >= _MIN_NORMAL and math.isfinite(2.0 * s2)):
        raise ParameterError(
            f"{shape} parameter {name} = {sigma!r} is out of range: scikit-fuzzy divides by "
            f"2*{name}**2, which must be a finite normal float, so {name} must lie in about "
            f"[1.5e-154, 9.4e153] (it returns NaN or raises OverflowError otherwise)"
        )


def _check_slope(shape, name, c):
    if c == 0.0:
        raise ParameterError(
            f"{shape} parameter {name} (slope, its sign sets the open side) must be non-zero, "
            f"got {c!r}: {name} = 0 is the constant 0.5 and gives NaN at infinite u"
        )


def _trimf_check(p):
    names = ("a", "b", "c")
    _check_order("trimf", names, p, "a <= b <= c", [(0, 1, False, ""), (1, 2, False, "")])
    a, _, c = p
    if a == c:
        raise ParameterError(
            f"trimf has zero width: a = c = {a!r}; need a < c "
            f"(a == b or b == c is a shoulder, which is fine)"
        )
    _check_width("trimf", names, p, 0, 1)
    _check_width("trimf", names, p, 1, 2)


def _trapmf_check(p):
    names = ("a", "b", "c", "d")
    _check_order(
        "trapmf",
        names,
        p,
        "a <= b <= c <= d",
        [(0, 1, False, ""), (1, 2, False, ""), (2, 3, False, "")],
    )
    a, _, _, d = p
    if a == d:
        raise ParameterError(
            f"trapmf has zero width: a = d = {a!r}; need a < d "
            f"(a == b or c == d is a shoulder, which is fine)"
        )
    _check_width("trapmf", names, p, 0, 1)
    _check_width("trapmf", names, p, 2, 3)


_STEP_NOTE = (
    " (a step: scikit-fuzzy divides 0 by 0 there and returns NaN or warns; "
    "use trapmf for a shoulder)"
)


def _s_check(shape):
    def check(p):
        names = ("a", "b")
        _check_order(shape, names, p, "a < b", [(0, 1, True, _STEP_NOTE)])
        _check_midpoint(shape, names, p, 0, 1)

    return check


def _pimf_check(p):
    names = ("a", "b", "c", "d")
    _check_order(
        "pimf",
        names,
        p,
        "a < b <= c < d",
        [(0, 1, True, _STEP_NOTE), (1, 2, False, ""), (2, 3, True, _STEP_NOTE)],
    )
    _check_midpoint("pimf", names, p, 0, 1)
    _check_midpoint("pimf", names, p, 2, 3)


def _gaussmf_check(p):
    _check_sigma("gaussmf", "sigma", p[1])


def _gauss2mf_check(p):
    names = ("mean1", "sigma1", "mean2", "sigma2")
    _check_order("gauss2mf", names, p, "mean1 <= mean2", [(0, 2, False, "")])
    _check_sigma("gauss2mf", "sigma1", p[1])
    _check_sigma("gauss2mf", "sigma2", p[3])


def _gbellmf_check(p):
    a, b, _ = p
    _check_positive("gbellmf", "a", a, "width")
    _check_positive("gbellmf", "b", b, "slope exponent; b <= 0 is a constant or an upturned bell")
    if not math.isfinite(2.0 * b):
        raise ParameterError(f"gbellmf parameter b = {b!r} is too large: 2*b overflows")


def _sigmf_check(p):
    _check_slope("sigmf", "c", p[1])


def _psigmf_check(p):
    _check_slope("psigmf", "c1", p[1])
    _check_slope("psigmf", "c2", p[3])


def _dsigmf_check(p):
    b1, c1, b2, c2 = p
    _check_slope("dsigmf", "c1", c1)
    _check_slope("dsigmf", "c2", c2)
    # f1 - f2 >= 0 for all u only with equal slopes: for c1 != c2 the faster sigmoid
    # falls below the slower one on one side, and the "membership" goes negative
    if c1 != c2:
        raise ParameterError(
            f"dsigmf parameters c1 = {c1!r} and c2 = {c2!r} must be equal: with different "
            f"slopes f1 - f2 is negative for some u, which is no membership degree "
            f"(use psigmf for a bump with two slopes)"
        )
    if not (b1 < b2 if c1 > 0 else b1 > b2):
        need = "b1 < b2 for c1 > 0" if c1 > 0 else "b1 > b2 for c1 < 0"
        raise ParameterError(
            f"dsigmf parameters b1 = {b1!r}, b2 = {b2!r} with c1 = c2 = {c1!r} must satisfy "
            f"{need}: otherwise f1 - f2 <= 0 everywhere"
        )


# ---------------------------------------------------------------------------------
# The registry
# ---------------------------------------------------------------------------------


def _unique(*points) -> tuple[float, ...]:
    return tuple(sorted(set(points)))


@dataclass(frozen=True)
class ShapeSpec:
    """Everything fuzzyship knows about one scikit-fuzzy shape.

    Every callable takes the parameters unpacked, in scikit-fuzzy's order.

    Attributes
    ----------
    name : str
        scikit-fuzzy's function name, e.g. ``'trapmf'``.
    code : int
        The shape's code for :func:`membership_eval`: its position in :data:`SHAPES`.
    param_names : tuple of str
        Parameter names as in scikit-fuzzy's signature.
    description : str
        One line on what the parameters mean.
    check : callable
        ``check(params)`` raises :class:`ParameterError` for a parameter set that is not
        a membership function (order, widths, signs); run after the generic checks.
    support, core, breakpoints : callable
        ``f(*params)``, see the properties of :class:`Membership`.
    param_roles : tuple of str
        What each parameter is, in :data:`PARAM_ROLES`: ``'position'`` (a speed on the
        axis) [m/s], ``'width'`` [m/s], ``'slope'`` [s/m] or ``'exponent'`` [-]. Unit
        conversion and tuning bounds follow from it.
    """

    name: str
    code: int
    param_names: tuple[str, ...]
    description: str
    check: Callable[[tuple[float, ...]], None]
    support: Callable[..., tuple[float, float]]
    core: Callable[..., tuple[float, float] | None]
    breakpoints: Callable[..., tuple[float, ...]]
    param_roles: tuple[str, ...] = ()

    def reference(self, x: np.ndarray, *params: float) -> np.ndarray:
        """Evaluate with :mod:`skfuzzy.membership` on a 1-d float array ``x``."""
        return _skfuzzy(self.name, x, params)


_LINE = (-_INF, _INF)

SHAPES: dict[str, ShapeSpec] = {
    s.name: s
    for s in [
        ShapeSpec(
            "trimf",
            _TRIMF,
            ("a", "b", "c"),
            "triangle: feet a and c, peak b; a <= b <= c, a < c",
            _trimf_check,
            lambda a, b, c: (a, c),
            lambda a, b, c: (b, b),
            lambda a, b, c: _unique(a, b, c),
            ('position', 'position', 'position'),
        ),
        ShapeSpec(
            "trapmf",
            _TRAPMF,
            ("a", "b", "c", "d"),
            "trapezoid: feet a and d, plateau [b, c]; a <= b <= c <= d, a < d",
            _trapmf_check,
            lambda a, b, c, d: (a, d),
            lambda a, b, c, d: (b, c),
            lambda a, b, c, d: _unique(a, b, c, d),
            ('position', 'position', 'position', 'position'),
        ),
        ShapeSpec(
            "gaussmf",
            _GAUSSMF,
            ("mean", "sigma"),
            "Gaussian: centre mean, standard deviation sigma > 0",
            _gaussmf_check,
            lambda mean, sigma: _LINE,
            lambda mean, sigma: (mean, mean),
            lambda mean, sigma: (),
            ('position', 'width'),
        ),
        ShapeSpec(
            "gauss2mf",
            _GAUSS2MF,
            ("mean1", "sigma1", "mean2", "sigma2"),
            "Gaussian left of mean1, 1 on [mean1, mean2], Gaussian right of mean2",
            _gauss2mf_check,
            lambda m1, s1, m2, s2: _LINE,
            lambda m1, s1, m2, s2: (m1, m2),
            lambda m1, s1, m2, s2: _unique(m1, m2),
            ('position', 'width', 'position', 'width'),
        ),
        ShapeSpec(
            "gbellmf",
            _GBELLMF,
            ("a", "b", "c"),
            "generalised bell 1/(1 + |(u - c)/a|**(2b)): width a > 0, exponent b > 0, centre c",
            _gbellmf_check,
            lambda a, b, c: _LINE,
            lambda a, b, c: (c, c),
            lambda a, b, c: (),
            ('width', 'exponent', 'position'),
        ),
        ShapeSpec(
            "sigmf",
            _SIGMF,
            ("b", "c"),
            "sigmoid 1/(1 + exp(-c (u - b))): centre b, slope c != 0 (c > 0 opens right)",
            _sigmf_check,
            lambda b, c: _LINE,
            lambda b, c: None,
            lambda b, c: (),
            ('position', 'slope'),
        ),
        ShapeSpec(
            "dsigmf",
            _DSIGMF,
            ("b1", "c1", "b2", "c2"),
            "difference of sigmoids f1 - f2: equal slopes c1 == c2 != 0, b1 before b2",
            _dsigmf_check,
            lambda b1, c1, b2, c2: _LINE,
            lambda b1, c1, b2, c2: None,
            lambda b1, c1, b2, c2: (),
            ('position', 'slope', 'position', 'slope'),
        ),
        ShapeSpec(
            "psigmf",
            _PSIGMF,
            ("b1", "c1", "b2", "c2"),
            "product of sigmoids f1 * f2: centres b1, b2, slopes c1, c2 != 0",
            _psigmf_check,
            lambda b1, c1, b2, c2: _LINE,
            lambda b1, c1, b2, c2: None,
            lambda b1, c1, b2, c2: (),
            ('position', 'slope', 'position', 'slope'),
        ),
        ShapeSpec(
            "pimf",
            _PIMF,
            ("a", "b", "c", "d"),
            "pi spline: rises on [a, b], 1 on [b, c], falls on [c, d]; a < b <= c < d",
            _pimf_check,
            lambda a, b, c, d: (a, d),
            lambda a, b, c, d: (b, c),
            lambda a, b, c, d: _unique(a, b, c, d),
            ('position', 'position', 'position', 'position'),
        ),
        ShapeSpec(
            "smf",
            _SMF,
            ("a", "b"),
            "S spline: 0 up to foot a, 1 from ceiling b on; a < b",
            _s_check("smf"),
            lambda a, b: (a, _INF),
            lambda a, b: (b, _INF),
            lambda a, b: (a, b),
            ('position', 'position'),
        ),
        ShapeSpec(
            "zmf",
            _ZMF,
            ("a", "b"),
            "Z spline: 1 up to ceiling a, 0 from foot b on; a < b",
            _s_check("zmf"),
            lambda a, b: (-_INF, b),
            lambda a, b: (-_INF, a),
            lambda a, b: (a, b),
            ('position', 'position'),
        ),
    ]
}

#: Parameter roles and the unit each has on the speed axis: ``speed`` [m/s],
#: ``inverse`` [s/m] or ``none`` [-].
PARAM_ROLES = {"position": "speed", "width": "speed", "slope": "inverse",
               "exponent": "none"}

def params_in_unit(shape: str, params, speed_unit: float) -> tuple[float, ...]:
    """A shape's parameters, given in SI, in another speed unit.

    Parameters
    ----------
    shape : str
        A name of :data:`SHAPES`.
    params : sequence of float
        Its parameters in SI: positions and widths [m/s], slopes [s/m].
    speed_unit : float
        The unit [m/s] to show them in (``1 / factor`` converts back to SI from a unit of
        ``factor`` m/s): positions and widths are divided by it, slopes multiplied
        (:data:`PARAM_ROLES`).

    Returns
    -------
    tuple of float
    """
    scale = {"speed": 1.0 / speed_unit, "inverse": speed_unit, "none": 1.0}
    return tuple(float(p) * scale[PARAM_ROLES[role]]
                 for p, role in zip(params, SHAPES[shape].param_roles, strict=True))


#: Shape name -> its code for :func:`membership_eval`: the position in :data:`SHAPES`.
SHAPE_CODES: dict[str, int] = {name: spec.code for name, spec in SHAPES.items()}


# ---------------------------------------------------------------------------------
# Generic validation
# ---------------------------------------------------------------------------------


def _spec_for(shape) -> ShapeSpec:
    if not isinstance(shape, str):
        raise ParameterError(
            f"membership shape must be a string such as 'trapmf', got {shape!r} "
            f"of type {type(shape).__name__}"
        )
    try:
        return SHAPES[shape]
    except KeyError:
        close = difflib.get_close_matches(shape.lower(), SHAPES, n=1, cutoff=0.5)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ParameterError(
            f"unknown membership shape {shape!r}{hint} Allowed shapes: {join(sorted(SHAPES))}"
        ) from None


def _as_params(spec: ShapeSpec, params) -> tuple[float, ...]:
    """Generic checks: a sequence of the right number of finite real numbers."""
    names = spec.param_names
    expected = f"{len(names)} real numbers ({', '.join(names)})"
    if isinstance(params, np.ndarray):
        if params.ndim != 1:
            raise ParameterError(
                f"{spec.name} params must be a 1-d sequence of {expected}, "
                f"got an array of shape {params.shape}"
            )
        values = params.tolist() if params.dtype.kind in "iuf" else list(params)
    elif isinstance(params, Sequence) and not isinstance(params, (str, bytes)):
        values = list(params)
    else:
        raise ParameterError(
            f"{spec.name} params must be a sequence (list or tuple) of {expected}, "
            f"got {params!r} of type {type(params).__name__}"
        )
    if len(values) != len(names):
        raise ParameterError(
            f"{spec.name} expects {len(names)} values ({', '.join(names)}), "
            f"got {len(values)}: {values!r}"
        )
    out = []
    for name, v in zip(names, values, strict=True):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real):
            raise ParameterError(
                f"{spec.name} parameter {name} must be a real number, "
                f"got {v!r} of type {type(v).__name__}"
            )
        try:
            x = float(v)
        except OverflowError:
            x = _INF
        if not math.isfinite(x):
            raise ParameterError(f"{spec.name} parameter {name} must be finite, got {v!r}")
        out.append(x)
    return tuple(out)


# ---------------------------------------------------------------------------------
# The public object
# ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Membership:
    """A validated membership function ``mu(u)`` of surge speed ``u`` [m/s].

    Parameters
    ----------
    shape : str
        One of scikit-fuzzy's shapes: ``'trimf'``, ``'trapmf'``, ``'gaussmf'``,
        ``'gauss2mf'``, ``'gbellmf'``, ``'sigmf'``, ``'dsigmf'``, ``'psigmf'``,
        ``'pimf'``, ``'smf'``, ``'zmf'`` (see :data:`SHAPES`).
    params : sequence of float
        The parameters in scikit-fuzzy's order and meaning, e.g. ``(a, b, c, d)`` for
        ``'trapmf'`` and ``(mean, sigma)`` for ``'gaussmf'``; stored as a tuple of
        Python floats. Speeds [m/s], except the sigmoid slopes ``c`` [s/m] and the
        bell exponent ``b`` [-].

    Raises
    ------
    ParameterError
        For an unknown shape, a wrong number or type of parameters, NaN or inf, and
        parameters that do not make a membership function (unsorted, zero width,
        ``sigma <= 0``, ...). The message names the shape, the parameter and the value.

    Notes
    -----
    Memberships are immutable; :meth:`with_params` returns a validated copy. Values
    are in ``[0, 1]`` for every valid parameter set, and NaN input gives NaN
    (scikit-fuzzy returns 1 for NaN in ``trapmf``, ``smf``, ``zmf``, ``pimf`` and
    ``gauss2mf``, and 0 in ``trimf``).

    Examples
    --------
    >>> mu = Membership("trapmf", (0.0, 0.0, 5.0, 8.0))  # left shoulder
    >>> float(mu(0.0)), float(mu(6.5)), mu.scalar(9.0), mu.support
    (1.0, 0.5, 0.0, (0.0, 8.0))
    """

    shape: str
    params: tuple[float, ...]
    _spec: ShapeSpec = field(init=False, repr=False, compare=False)
    _code: int = field(init=False, repr=False, compare=False)
    # the kernel's parameter array; private and writable so that the kernel sees the
    # same array type as callers' own (writable) parameter tables
    _p: np.ndarray = field(init=False, repr=False, compare=False)
    _p_view: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        spec = _spec_for(self.shape)
        params = _as_params(spec, self.params)
        spec.check(params)
        p = np.zeros(4)
        p[: len(params)] = params
        view = p.view()
        view.flags.writeable = False
        object.__setattr__(self, "params", params)
        object.__setattr__(self, "_spec", spec)
        object.__setattr__(self, "_code", spec.code)
        object.__setattr__(self, "_p", p)
        object.__setattr__(self, "_p_view", view)

    def __reduce__(self):
        # rebuild (and revalidate) from the public fields, not the cached arrays
        return (type(self), (self.shape, self.params))

    # -- evaluation ----------------------------------------------------------------

    @property
    def code(self) -> int:
        """The shape's code for :func:`membership_eval` (``SHAPE_CODES[shape]``)."""
        return self._code

    @property
    def param_array(self) -> np.ndarray:
        """:attr:`params` as a read-only float64 array of length 4, padded with 0.0."""
        return self._p_view

    def __call__(self, u) -> np.ndarray:
        """``mu(u)`` [-] at speeds ``u`` [m/s] of any shape; a float array of that shape.

        Evaluated by the compiled kernel :func:`membership_eval` (no scikit-fuzzy
        call, no numpy warnings); ``u = +-inf`` gives the limits, NaN gives NaN.
        """
        return _evaluate(self._code, self._p, u)[0]

    def scalar(self, u: float) -> float:
        """``mu(u)`` [-] for a single real ``u`` [m/s], as a Python float.

        No validation: pass a float (or int), not an array. The same kernel as
        :meth:`__call__`, so the two agree bit for bit.

        Parameters
        ----------
        u : float
            Speed [m/s].
        """
        return membership_eval(self._code, self._p, float(u))[0]

    def derivative(self, u) -> np.ndarray:
        """``d mu/du`` [1/(m/s)] at speeds ``u`` [m/s] of any shape.

        At a kink of ``trimf``/``trapmf`` the mean of the two one-sided slopes is
        returned (the convention of :mod:`fuzzyship.propulsion`); a shoulder's jump
        adds nothing (``trimf (0, 0, 2)`` gives -1/4 at 0), and the centre of a
        ``gbellmf`` gives 0, also for ``b < 1/2`` where it is a cusp. The splines and
        Gaussians are C1, so there is no ambiguity. NaN gives NaN.

        Parameters
        ----------
        u : float or array_like
            Speeds [m/s], any shape.
        """
        return _evaluate(self._code, self._p, u)[1]

    def reference(self, u) -> np.ndarray:
        """``mu(u)`` evaluated by :mod:`skfuzzy.membership` itself, for cross-checks.

        ``u`` may have any shape (scikit-fuzzy itself takes only 1-d arrays); overflow
        warnings from scikit-fuzzy's exponential tails are silenced (their value, 0,
        is right). Note scikit-fuzzy's own answers for NaN input (see the class notes).

        Parameters
        ----------
        u : float or array_like
            Speeds [m/s], any shape.
        """
        x = _as_speed(u)
        with np.errstate(over="ignore"):
            y = self._spec.reference(np.array(x.reshape(-1)), *self.params)
        return np.asarray(y, dtype=float).reshape(x.shape)

    # -- geometry --------------------------------------------------------------------

    @property
    def param_names(self) -> tuple[str, ...]:
        """Names of :attr:`params`, as in scikit-fuzzy's signature."""
        return self._spec.param_names

    @property
    def support(self) -> tuple[float, float]:
        """``(lo, hi)`` [m/s]: the closure of ``{u : mu(u) > 0}``; may be -inf/inf.

        ``(a, c)`` for ``trimf``, ``(a, d)`` for ``trapmf`` and ``pimf``,
        ``(a, inf)`` for ``smf``, ``(-inf, b)`` for ``zmf`` and the whole line for the
        Gaussian, bell and sigmoid shapes (positive everywhere, even where the float
        value underflows to 0).
        """
        return self._spec.support(*self.params)

    @property
    def core(self) -> tuple[float, float] | None:
        """``(lo, hi)`` [m/s] where ``mu == 1``, or None for shapes that never reach 1.

        The sigmoid shapes (``sigmf``, ``dsigmf``, ``psigmf``) have no core, although
        their float values round to 1.0 far enough out.
        """
        return self._spec.core(*self.params)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Sorted distinct speeds [m/s] where a piecewise shape switches formula.

        The parameters of ``trimf``, ``trapmf``, ``pimf``, ``smf`` and ``zmf`` and the
        means of ``gauss2mf``; empty for the smooth shapes. The midpoints of the splines
        (where ``mu = 0.5`` and the curve stays C1) are not included.
        """
        return self._spec.breakpoints(*self.params)

    # -- copies and plain data ---------------------------------------------------------

    def with_params(self, params) -> Membership:
        """A validated copy with new parameters (same shape), e.g. for the tuner.

        Parameters
        ----------
        params : sequence of float
            As for the class: speeds [m/s], sigmoid slopes [s/m], bell exponents [-].
        """
        return type(self)(self.shape, params)

    def to_dict(self) -> dict:
        """``{'shape': str, 'params': [float, ...]}`` of plain Python objects."""
        return {"shape": self.shape, "params": list(self.params)}

    @classmethod
    def from_dict(cls, d) -> Membership:
        """Inverse of :meth:`to_dict`; refuses missing and unknown keys.

        Parameters
        ----------
        d : mapping
            Exactly the keys ``'shape'`` (str) and ``'params'`` (speeds [m/s], sigmoid
            slopes [s/m], bell exponents [-]).
        """
        if not isinstance(d, Mapping):
            raise ParameterError(
                f"a membership dict must be a mapping with keys 'shape' and 'params', "
                f"got {d!r} of type {type(d).__name__}"
            )
        missing = [k for k in ("shape", "params") if k not in d]
        unknown = sorted(str(k) for k in d if k not in ("shape", "params"))
        if missing or unknown:
            parts = []
            if missing:
                parts.append(f"missing {join(missing)}")
            if unknown:
                parts.append(f"unknown {join(unknown)}")
            raise ParameterError(
                f"membership dict needs exactly the keys 'shape' and 'params': "
                f"{'; '.join(parts)} in {dict(d)!r}"
            )
        return cls(d["shape"], d["params"])


def _as_speed(u) -> np.ndarray:
    return check_real("speed u", u)


def membership(shape: str, params) -> Membership:
    """Build a validated :class:`Membership`, e.g. ``membership('trimf', [0, 2, 4])``."""
    return Membership(shape, params)
