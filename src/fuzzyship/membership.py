"""Validated membership functions over surge speed, in scikit-fuzzy's shapes.

A regime's membership ``mu(u)`` is one of the eleven shapes of
:mod:`skfuzzy.membership` (scikit-fuzzy 0.5.0), with the same parameter order and
meaning. scikit-fuzzy checks its parameters with ``assert`` (gone under ``python -O``),
returns NaN for some degenerate ones and costs ~40 us per call even on one speed, so
this module

* validates every parameter set *before* anything is evaluated, raising
  :class:`~fuzzyship.errors.ParameterError` with the shape, parameter and value;
* evaluates with its own numpy code, :meth:`Membership.__call__`, which uses the very
  formulas of scikit-fuzzy (agreement to 1e-12 is tested, most values are bit for bit
  the same) but never warns, takes any array shape and propagates NaN;
* has a pure-Python path, :meth:`Membership.scalar`, for one float (no numpy);
* keeps :meth:`Membership.reference`, the evaluation through scikit-fuzzy itself, for
  cross-checks.

The mathematics lives in plain functions, collected per shape in the registry
:data:`SHAPES`; :class:`Membership` is a thin, immutable wrapper around them.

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
  ``(1 - f2) - (1 - f1)`` there instead (within 3e-16 of scikit-fuzzy).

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

import numpy as np

from .errors import ParameterError, join

__all__ = ["SHAPES", "ShapeSpec", "Membership", "membership"]

_INF = math.inf
_NAN = math.nan
_MIN_NORMAL = sys.float_info.min  # smallest positive normal float


# ---------------------------------------------------------------------------------
# Building blocks of the numpy path
# ---------------------------------------------------------------------------------


def _clip(u, lo, hi):
    # np.minimum/np.maximum propagate NaN and are faster than np.clip on tiny arrays
    return np.minimum(np.maximum(u, lo), hi)


def _ramp_up(u, a, b):
    """0 for ``u <= a``, ``(u - a)/(b - a)`` on ``[a, b]``, 1 above; a step if a == b."""
    if a < b:
        return (_clip(u, a, b) - a) / (b - a)  # in [0, 1]: no overflow, no warning
    return (u >= a).astype(float)


def _ramp_down(u, c, d):
    """1 for ``u <= c``, ``(d - u)/(d - c)`` on ``[c, d]``, 0 above; a step if c == d."""
    if c < d:
        return (d - _clip(u, c, d)) / (d - c)
    return (u <= d).astype(float)


def _piecewise_linear_slope(u, a, pieces):
    """Slope of a piecewise-linear function, 0 outside ``[a, last knot]``.

    ``pieces`` is ``[(lo, hi, slope), ...]`` from left to right; empty pieces
    (shoulders) are dropped. At a knot the mean of the two one-sided slopes is
    returned (the convention of :mod:`fuzzyship.propulsion`); a jump counts as 0.
    """
    knots, slopes = [a], [0.0]
    for lo, hi, s in pieces:
        if hi > lo:
            knots.append(hi)
            slopes.append(s)
    slopes.append(0.0)
    k, s = np.asarray(knots), np.asarray(slopes)
    d = 0.5 * (s[np.searchsorted(k, u, side="left")] + s[np.searchsorted(k, u, side="right")])
    return np.where(np.isnan(u), np.nan, d)


def _sigmoid(u, b, c):
    """``1/(1 + exp(-c (u - b)))`` exactly as scikit-fuzzy writes it (overflow -> 0)."""
    with np.errstate(over="ignore"):
        return 1.0 / (1.0 + np.exp(-c * (u - b)))


def _sigmoid_and_slope(u, b, c):
    """Sigmoid ``s`` and its derivative ``c s (1 - s)``, overflow-free."""
    with np.errstate(over="ignore"):
        z = c * (u - b)
    e = np.exp(-np.abs(z))  # in [0, 1]
    s = np.where(z >= 0, 1.0 / (1.0 + e), e / (1.0 + e))
    return s, c * e / (1.0 + e) ** 2


def _gauss(u, mean, sigma):
    """scikit-fuzzy's ``exp(-(u - mean)**2 / (2 sigma**2))``; ``(u - mean)**2`` may be inf."""
    with np.errstate(over="ignore"):
        return np.exp(-((u - mean) ** 2.0) / (2 * sigma**2.0))


def _gauss_slope(u, mean, sigma):
    uc = _clip(u, mean - 40.0 * sigma, mean + 40.0 * sigma)  # exp(-800) == 0: no inf*0
    with np.errstate(over="ignore"):
        return -(uc - mean) / sigma**2 * np.exp(-((uc - mean) ** 2.0) / (2 * sigma**2))


# ---------------------------------------------------------------------------------
# Shapes: numpy value, numpy derivative, pure-Python value
# ---------------------------------------------------------------------------------
# Each numpy function takes a float array ``u`` and the parameters in scikit-fuzzy's
# order. The branch conditions reproduce scikit-fuzzy's at the breakpoints (which
# formula wins at u == midpoint, which value at u == a) so that the two agree there.


def _trimf(u, a, b, c):
    return np.minimum(_ramp_up(u, a, b), _ramp_down(u, b, c))


def _trimf_slope(u, a, b, c):
    pieces = [(a, b, 1.0 / (b - a) if b > a else 0.0), (b, c, -1.0 / (c - b) if c > b else 0.0)]
    return _piecewise_linear_slope(u, a, pieces)


def _trimf_scalar(a, b, c):
    wl, wr = b - a, c - b

    def mu(u):
        if u < b:
            return (u - a) / wl if u > a else 0.0
        if u <= b:
            return 1.0
        if u < c:
            return (c - u) / wr
        return 0.0 if u >= c else _NAN

    return mu


def _trapmf(u, a, b, c, d):
    y = np.minimum(_ramp_up(u, a, b), _ramp_down(u, c, d))
    if a == b and c == d:  # a rectangle: only comparisons, so put NaN back
        y = np.where(np.isnan(u), np.nan, y)
    return y


def _trapmf_slope(u, a, b, c, d):
    pieces = [
        (a, b, 1.0 / (b - a) if b > a else 0.0),
        (b, c, 0.0),
        (c, d, -1.0 / (d - c) if d > c else 0.0),
    ]
    return _piecewise_linear_slope(u, a, pieces)


def _trapmf_scalar(a, b, c, d):
    wl, wr = b - a, d - c

    def mu(u):
        if u < b:
            return (u - a) / wl if u > a else 0.0
        if u <= c:
            return 1.0
        if u < d:
            return (d - u) / wr
        return 0.0 if u >= d else _NAN

    return mu


def _smf(u, a, b):
    w, m = b - a, (a + b) / 2.0
    uc = _clip(u, a, b)
    # Eq. of skfuzzy.smf; at u == m its second branch wins
    return np.where(uc < m, 2.0 * ((uc - a) / w) ** 2.0, 1.0 - 2.0 * ((uc - b) / w) ** 2.0)


def _smf_slope(u, a, b):
    w, m = b - a, (a + b) / 2.0
    uc = _clip(u, a, b)
    return np.where(uc < m, 4.0 * (uc - a), 4.0 * (b - uc)) / (w * w)


def _smf_scalar(a, b):
    w, m = b - a, (a + b) / 2.0

    def mu(u):
        if u <= a:
            return 0.0
        if u >= b:
            return 1.0
        if u < m:
            t = (u - a) / w
            return 2.0 * t * t
        t = (u - b) / w  # also NaN
        return 1.0 - 2.0 * t * t

    return mu


def _zmf(u, a, b):
    w, m = b - a, (a + b) / 2.0
    uc = _clip(u, a, b)
    # Eq. of skfuzzy.zmf; at u == m its second branch wins
    return np.where(uc < m, 1.0 - 2.0 * ((uc - a) / w) ** 2.0, 2.0 * ((uc - b) / w) ** 2.0)


def _zmf_slope(u, a, b):
    return -_smf_slope(u, a, b)


def _zmf_scalar(a, b):
    w, m = b - a, (a + b) / 2.0

    def mu(u):
        if u <= a:
            return 1.0
        if u >= b:
            return 0.0
        if u < m:
            t = (u - a) / w
            return 1.0 - 2.0 * t * t
        t = (u - b) / w  # also NaN
        return 2.0 * t * t

    return mu


def _pimf(u, a, b, c, d):
    w1, m1, w2, m2 = b - a, (a + b) / 2.0, d - c, (c + d) / 2.0
    ul, ur = _clip(u, a, b), _clip(u, c, d)
    # Eq. of skfuzzy.pimf: unlike smf, the rising half uses its first branch at u == m1
    rise = np.where(ul <= m1, 2.0 * ((ul - a) / w1) ** 2.0, 1.0 - 2.0 * ((ul - b) / w1) ** 2.0)
    fall = np.where(ur < m2, 1.0 - 2.0 * ((ur - c) / w2) ** 2.0, 2.0 * ((ur - d) / w2) ** 2.0)
    return np.minimum(rise, fall)  # rise == 1 right of b, fall == 1 left of c


def _pimf_slope(u, a, b, c, d):
    return _smf_slope(u, a, b) + _zmf_slope(u, c, d)  # each is 0 outside its own half


def _pimf_scalar(a, b, c, d):
    w1, m1, w2, m2 = b - a, (a + b) / 2.0, d - c, (c + d) / 2.0

    def mu(u):
        if u <= a or u >= d:
            return 0.0
        if u < b:
            if u <= m1:
                t = (u - a) / w1
                return 2.0 * t * t
            t = (u - b) / w1
            return 1.0 - 2.0 * t * t
        if u <= c:
            return 1.0
        if u < m2:
            t = (u - c) / w2
            return 1.0 - 2.0 * t * t
        t = (u - d) / w2  # also NaN
        return 2.0 * t * t

    return mu


def _gaussmf(u, mean, sigma):
    return _gauss(u, mean, sigma)


def _gaussmf_slope(u, mean, sigma):
    return _gauss_slope(u, mean, sigma)


def _gaussmf_scalar(mean, sigma):
    den = 2 * sigma**2.0

    def mu(u):
        e = u - mean
        return math.exp(-(e * e) / den)  # e*e may be inf, never raises

    return mu


def _gauss2mf(u, mean1, sigma1, mean2, sigma2):
    # left Gaussian up to mean1, 1 on [mean1, mean2], right Gaussian above mean2
    return _gauss(np.minimum(u, mean1), mean1, sigma1) * _gauss(np.maximum(u, mean2), mean2, sigma2)


def _gauss2mf_slope(u, mean1, sigma1, mean2, sigma2):
    return _gauss_slope(np.minimum(u, mean1), mean1, sigma1) + _gauss_slope(
        np.maximum(u, mean2), mean2, sigma2
    )


def _gauss2mf_scalar(mean1, sigma1, mean2, sigma2):
    den1, den2 = 2 * sigma1**2.0, 2 * sigma2**2.0

    def mu(u):
        if u <= mean1:
            e = u - mean1
            return math.exp(-(e * e) / den1)
        if u > mean2:
            e = u - mean2
            return math.exp(-(e * e) / den2)
        return 1.0 if u == u else _NAN

    return mu


def _gbellmf(u, a, b, c):
    with np.errstate(over="ignore"):
        return 1.0 / (1.0 + np.abs((u - c) / a) ** (2 * b))


def _gbellmf_slope(u, a, b, c):
    # d mu/du = -2b mu (1 - mu) / (u - c); mu (1 - mu) = R/(1 + R)**2 with
    # R = min(t, 1/t)**(2b), t = |u - c|/a, which never overflows
    p = 2.0 * b
    with np.errstate(over="ignore"):
        t = np.abs(u - c) / a
        r = np.divide(1.0, t, out=np.array(t, dtype=float), where=t > 1.0)
        big_r = r**p
        num = -p * big_r / (1.0 + big_r) ** 2
        den = u - c
    out = np.zeros(np.shape(num))
    # 0 at the centre (mean of the one-sided slopes; a cusp when b < 1/2)
    return np.divide(num, den, out=out, where=den != 0.0)


def _gbellmf_scalar(a, b, c):
    p = 2 * b

    def mu(u):
        try:
            return 1.0 / (1.0 + abs((u - c) / a) ** p)
        except OverflowError:  # t**p beyond the float range: mu underflows to 0
            return 0.0

    return mu


def _sigmf(u, b, c):
    return _sigmoid(u, b, c)


def _sigmf_slope(u, b, c):
    return _sigmoid_and_slope(u, b, c)[1]


def _logistic(z):
    """``1/(1 + exp(-z))`` for one float, as scikit-fuzzy writes it (overflow -> 0)."""
    try:
        return 1.0 / (1.0 + math.exp(-z))
    except OverflowError:
        return 0.0


def _sigmoid_scalar(nc, b):
    # one sigmoid 1/(1 + exp(-c (u - b))) with nc = -c, inlined for speed
    def s(u):
        try:
            return 1.0 / (1.0 + math.exp(nc * (u - b)))
        except OverflowError:
            return 0.0

    return s


def _sigmf_scalar(b, c):
    return _sigmoid_scalar(-c, b)


def _dsigmf(u, b1, c1, b2, c2):
    # f1 - f2 with z1 = c (u - b1) > z2 = c (u - b2) (validation makes c1 == c2 = c).
    # Where both sigmoids exceed 1/2, scikit-fuzzy's f1 - f2 cancels (to exactly 0 once
    # both round to 1); there use the identity f1 - f2 = (1 - f2) - (1 - f1).
    with np.errstate(over="ignore"):
        z1, z2 = c1 * (u - b1), c2 * (u - b2)
        direct = 1.0 / (1.0 + np.exp(-z1)) - 1.0 / (1.0 + np.exp(-z2))
        upper = 1.0 / (1.0 + np.exp(z2)) - 1.0 / (1.0 + np.exp(z1))
    # clipped at 0 against rounding: f1 > f2 mathematically
    return np.maximum(np.where(z2 > 0.0, upper, direct), 0.0)


def _dsigmf_slope(u, b1, c1, b2, c2):
    return _sigmoid_and_slope(u, b1, c1)[1] - _sigmoid_and_slope(u, b2, c2)[1]


def _dsigmf_scalar(b1, c1, b2, c2):
    s = _logistic

    def mu(u):
        z1, z2 = c1 * (u - b1), c2 * (u - b2)
        y = s(-z2) - s(-z1) if z2 > 0.0 else s(z1) - s(z2)  # see _dsigmf
        return 0.0 if y < 0.0 else y

    return mu


def _psigmf(u, b1, c1, b2, c2):
    return _sigmoid(u, b1, c1) * _sigmoid(u, b2, c2)


def _psigmf_slope(u, b1, c1, b2, c2):
    s1, d1 = _sigmoid_and_slope(u, b1, c1)
    s2, d2 = _sigmoid_and_slope(u, b2, c2)
    return d1 * s2 + s1 * d2


def _psigmf_scalar(b1, c1, b2, c2):
    s1, s2 = _sigmoid_scalar(-c1, b1), _sigmoid_scalar(-c2, b2)

    def mu(u):
        return s1(u) * s2(u)

    return mu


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
    param_names : tuple of str
        Parameter names as in scikit-fuzzy's signature.
    description : str
        One line on what the parameters mean.
    check : callable
        ``check(params)`` raises :class:`ParameterError` for a parameter set that is not
        a membership function (order, widths, signs); run after the generic checks.
    evaluate : callable
        ``evaluate(u, *params)``: the numpy path on a float array ``u``.
    derivative : callable
        ``derivative(u, *params)``: ``d mu/du`` [1/(m/s)] on a float array ``u``.
    make_scalar : callable
        ``make_scalar(*params)`` returns ``mu(u: float) -> float`` (``math`` only).
    support, core, breakpoints : callable
        ``f(*params)``, see the properties of :class:`Membership`.
    """

    name: str
    param_names: tuple[str, ...]
    description: str
    check: Callable[[tuple[float, ...]], None]
    evaluate: Callable[..., np.ndarray]
    derivative: Callable[..., np.ndarray]
    make_scalar: Callable[..., Callable[[float], float]]
    support: Callable[..., tuple[float, float]]
    core: Callable[..., tuple[float, float] | None]
    breakpoints: Callable[..., tuple[float, ...]]

    def reference(self, x: np.ndarray, *params: float) -> np.ndarray:
        """Evaluate with :mod:`skfuzzy.membership` on a 1-d float array ``x``."""
        return _skfuzzy(self.name, x, params)


_LINE = (-_INF, _INF)

SHAPES: dict[str, ShapeSpec] = {
    s.name: s
    for s in [
        ShapeSpec(
            "trimf",
            ("a", "b", "c"),
            "triangle: feet a and c, peak b; a <= b <= c, a < c",
            _trimf_check,
            _trimf,
            _trimf_slope,
            _trimf_scalar,
            lambda a, b, c: (a, c),
            lambda a, b, c: (b, b),
            lambda a, b, c: _unique(a, b, c),
        ),
        ShapeSpec(
            "trapmf",
            ("a", "b", "c", "d"),
            "trapezoid: feet a and d, plateau [b, c]; a <= b <= c <= d, a < d",
            _trapmf_check,
            _trapmf,
            _trapmf_slope,
            _trapmf_scalar,
            lambda a, b, c, d: (a, d),
            lambda a, b, c, d: (b, c),
            lambda a, b, c, d: _unique(a, b, c, d),
        ),
        ShapeSpec(
            "gaussmf",
            ("mean", "sigma"),
            "Gaussian: centre mean, standard deviation sigma > 0",
            _gaussmf_check,
            _gaussmf,
            _gaussmf_slope,
            _gaussmf_scalar,
            lambda mean, sigma: _LINE,
            lambda mean, sigma: (mean, mean),
            lambda mean, sigma: (),
        ),
        ShapeSpec(
            "gauss2mf",
            ("mean1", "sigma1", "mean2", "sigma2"),
            "Gaussian left of mean1, 1 on [mean1, mean2], Gaussian right of mean2",
            _gauss2mf_check,
            _gauss2mf,
            _gauss2mf_slope,
            _gauss2mf_scalar,
            lambda m1, s1, m2, s2: _LINE,
            lambda m1, s1, m2, s2: (m1, m2),
            lambda m1, s1, m2, s2: _unique(m1, m2),
        ),
        ShapeSpec(
            "gbellmf",
            ("a", "b", "c"),
            "generalised bell 1/(1 + |(u - c)/a|**(2b)): width a > 0, exponent b > 0, centre c",
            _gbellmf_check,
            _gbellmf,
            _gbellmf_slope,
            _gbellmf_scalar,
            lambda a, b, c: _LINE,
            lambda a, b, c: (c, c),
            lambda a, b, c: (),
        ),
        ShapeSpec(
            "sigmf",
            ("b", "c"),
            "sigmoid 1/(1 + exp(-c (u - b))): centre b, slope c != 0 (c > 0 opens right)",
            _sigmf_check,
            _sigmf,
            _sigmf_slope,
            _sigmf_scalar,
            lambda b, c: _LINE,
            lambda b, c: None,
            lambda b, c: (),
        ),
        ShapeSpec(
            "dsigmf",
            ("b1", "c1", "b2", "c2"),
            "difference of sigmoids f1 - f2: equal slopes c1 == c2 != 0, b1 before b2",
            _dsigmf_check,
            _dsigmf,
            _dsigmf_slope,
            _dsigmf_scalar,
            lambda b1, c1, b2, c2: _LINE,
            lambda b1, c1, b2, c2: None,
            lambda b1, c1, b2, c2: (),
        ),
        ShapeSpec(
            "psigmf",
            ("b1", "c1", "b2", "c2"),
            "product of sigmoids f1 * f2: centres b1, b2, slopes c1, c2 != 0",
            _psigmf_check,
            _psigmf,
            _psigmf_slope,
            _psigmf_scalar,
            lambda b1, c1, b2, c2: _LINE,
            lambda b1, c1, b2, c2: None,
            lambda b1, c1, b2, c2: (),
        ),
        ShapeSpec(
            "pimf",
            ("a", "b", "c", "d"),
            "pi spline: rises on [a, b], 1 on [b, c], falls on [c, d]; a < b <= c < d",
            _pimf_check,
            _pimf,
            _pimf_slope,
            _pimf_scalar,
            lambda a, b, c, d: (a, d),
            lambda a, b, c, d: (b, c),
            lambda a, b, c, d: _unique(a, b, c, d),
        ),
        ShapeSpec(
            "smf",
            ("a", "b"),
            "S spline: 0 up to foot a, 1 from ceiling b on; a < b",
            _s_check("smf"),
            _smf,
            _smf_slope,
            _smf_scalar,
            lambda a, b: (a, _INF),
            lambda a, b: (b, _INF),
            lambda a, b: (a, b),
        ),
        ShapeSpec(
            "zmf",
            ("a", "b"),
            "Z spline: 1 up to ceiling a, 0 from foot b on; a < b",
            _s_check("zmf"),
            _zmf,
            _zmf_slope,
            _zmf_scalar,
            lambda a, b: (-_INF, b),
            lambda a, b: (-_INF, a),
            lambda a, b: (a, b),
        ),
    ]
}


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
        Python floats.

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
    _scalar: Callable[[float], float] = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        spec = _spec_for(self.shape)
        params = _as_params(spec, self.params)
        spec.check(params)
        object.__setattr__(self, "params", params)
        object.__setattr__(self, "_spec", spec)
        object.__setattr__(self, "_scalar", spec.make_scalar(*params))

    def __reduce__(self):
        # the compiled scalar closure cannot be pickled; rebuild from the fields
        return (type(self), (self.shape, self.params))

    # -- evaluation ----------------------------------------------------------------

    def __call__(self, u) -> np.ndarray:
        """``mu(u)`` [-] at speeds ``u`` [m/s] of any shape; a float array of that shape.

        Uses numpy only (no scikit-fuzzy call) and never emits numpy warnings;
        ``u = +-inf`` gives the limits, NaN gives NaN.
        """
        x = _as_speed(u)
        return np.asarray(self._spec.evaluate(x, *self.params), dtype=float)

    def scalar(self, u: float) -> float:
        """``mu(u)`` for a single real ``u`` [m/s], in plain Python (``math`` only).

        No validation and no numpy: pass a float (or int), not an array. Agrees with
        :meth:`__call__` to rounding (1e-15).
        """
        return self._scalar(u)

    def derivative(self, u) -> np.ndarray:
        """``d mu/du`` [1/(m/s)] at speeds ``u`` [m/s] of any shape.

        At a kink of ``trimf``/``trapmf`` the mean of the two one-sided slopes is
        returned (the convention of :mod:`fuzzyship.propulsion`); a shoulder's jump
        adds nothing (``trimf (0, 0, 2)`` gives -1/4 at 0), and the centre of a
        ``gbellmf`` gives 0, also for ``b < 1/2`` where it is a cusp. The splines and
        Gaussians are C1, so there is no ambiguity. NaN gives NaN.
        """
        x = _as_speed(u)
        return np.asarray(self._spec.derivative(x, *self.params), dtype=float)

    def reference(self, u) -> np.ndarray:
        """``mu(u)`` evaluated by :mod:`skfuzzy.membership` itself, for cross-checks.

        ``u`` may have any shape (scikit-fuzzy itself takes only 1-d arrays); overflow
        warnings from scikit-fuzzy's exponential tails are silenced (their value, 0,
        is right). Note scikit-fuzzy's own answers for NaN input (see the class notes).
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
        """A validated copy with new ``params`` (same shape), e.g. for the tuner."""
        return type(self)(self.shape, params)

    def to_dict(self) -> dict:
        """``{'shape': str, 'params': [float, ...]}`` of plain Python objects."""
        return {"shape": self.shape, "params": list(self.params)}

    @classmethod
    def from_dict(cls, d) -> Membership:
        """Inverse of :meth:`to_dict`; refuses missing and unknown keys."""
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
    try:
        return np.asarray(u, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(
            f"speed u must be a real number or an array of numbers [m/s], got {u!r}"
        ) from None


def membership(shape: str, params) -> Membership:
    """Build a validated :class:`Membership`, e.g. ``membership('trimf', [0, 2, 4])``."""
    return Membership(shape, params)
