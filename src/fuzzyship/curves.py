"""Hull resistance curves R(u): force [N] against surge speed [m/s].

Three kinds are accepted everywhere a curve is expected:

* :class:`PowerLaw`, ``R(u) = coefficient * |u|**(exponent - 1) * u`` (eq. 1.2 of the
  paper, extended to astern speeds so that R is odd and resists motion both ways);
* :class:`TabulatedResistance`, measured or estimated points joined by a
  shape-preserving monotone (PCHIP) interpolant;
* any plain callable ``R(u)``, wrapped by :func:`as_curve` into
  :class:`CallableResistance`.

Each curve can report the extreme values of ``R(u) - slope*u`` on an interval
(:meth:`ResistanceCurve.line_extrema`): the two supporting lines of
:mod:`fuzzyship.linearize` are built from them. Power laws, polynomials and tables do
this exactly (their candidate sets hold every extremum), so they are
:attr:`~ResistanceCurve.certified`. A plain callable is searched on samples; given a
bound on ``|R'|`` (``CallableResistance(..., derivative_bound=L)``) the search is
certified between the samples (``docs/ts_model.md`` §4), and without one the curve is
flagged ``certified = False``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy import interpolate, optimize

from .errors import (
    DomainError,
    ParameterError,
    check_finite,
    check_increasing,
    check_positive,
    check_real,
)

__all__ = [
    "ResistanceCurve",
    "PowerLaw",
    "PolynomialResistance",
    "TabulatedResistance",
    "CallableResistance",
    "as_curve",
    "PowerLawFit",
    "fit_power_law",
]


@dataclass(frozen=True)
class LineExtrema:
    """Extremes of ``g(u) = R(u) - slope*u`` on ``[u_a, u_b]``."""

    argmax: float  # [m/s]
    max: float  # [N]
    argmin: float  # [m/s]
    min: float  # [N]


def _extrema_from_candidates(curve, slope, candidates) -> LineExtrema:
    u = np.unique(np.asarray(candidates, dtype=float))
    g = curve(u) - slope * u
    i, j = int(np.argmax(g)), int(np.argmin(g))
    return LineExtrema(float(u[i]), float(g[i]), float(u[j]), float(g[j]))


class ResistanceCurve:
    """Base class: a vectorised resistance curve ``R(u)`` [N] of speed ``u`` [m/s].

    Subclasses implement :meth:`__call__`, :meth:`derivative` and, where they can do
    better than a numerical search, :meth:`line_extrema`.
    """

    #: Speeds [m/s] on which the curve is defined, ``(low, high)``.
    domain: tuple[float, float] = (-math.inf, math.inf)

    def __call__(self, u):  # pragma: no cover - abstract
        """Resistance R [N] at speeds ``u`` [m/s] (implemented by subclasses)."""
        raise NotImplementedError

    def derivative(self, u):
        """dR/du [N s/m], by central differences unless a subclass knows better.

        Parameters
        ----------
        u : float or array_like
            Speeds [m/s], any shape.
        """
        u = check_real("u", u)  # a bool, text or masked entry is not a speed
        h = 1e-6 * np.maximum(1.0, np.abs(u))
        lo, hi = self.domain
        up = np.minimum(u + h, hi)
        dn = np.maximum(u - h, lo)
        return (self(up) - self(dn)) / (up - dn)

    def check_interval(self, u_a: float, u_b: float) -> None:
        """Raise :class:`DomainError` unless ``[u_a, u_b]`` lies inside :attr:`domain`.

        Parameters
        ----------
        u_a, u_b : float
            Interval ends [m/s].
        """
        lo, hi = self.domain
        if u_a < lo or u_b > hi:
            raise DomainError(
                f"interval [{u_a!r}, {u_b!r}] m/s leaves the curve's domain [{lo!r}, {hi!r}] m/s"
            )

    @property
    def certified(self) -> bool:
        """Whether :meth:`line_extrema` is proven: its max and min of ``R(u) - slope*u``
        are the true extremes (to rounding) or bounds on them, so the supporting lines
        built from them satisfy ``R_lo <= R <= R_hi`` everywhere, not only at samples.

        False here: the base class searches samples. True for curves whose candidate
        sets are exact (:class:`PowerLaw`, :class:`PolynomialResistance`,
        :class:`TabulatedResistance`) and for any curve whose :meth:`slope_bound`
        gives a bound (``docs/ts_model.md`` §4).
        """
        return False

    @property
    def increasing(self) -> bool:
        """Whether R increases with speed on all of :attr:`domain` by construction, so a
        current interval's worst case is at its ends (``docs/uncertainty.md`` §3).

        False here: a black box may fall somewhere. True for :class:`PowerLaw`,
        :class:`PolynomialResistance` (coefficients >= 0) and
        :class:`TabulatedResistance` (increasing values, a monotone interpolant).
        """
        return False

    def slope_bound(self, u_a: float, u_b: float) -> float | None:
        """A bound ``L >= |dR/du|`` [N s/m] on ``[u_a, u_b]``, or None if unknown.

        With a bound the sampled search of :meth:`line_extrema` is certified between
        its samples; a subclass that provides one should also report
        :attr:`certified` True.

        Parameters
        ----------
        u_a, u_b : float
            Interval ends [m/s], ``u_a < u_b``.
        """
        return None

    def line_extrema(self, u_a: float, u_b: float, slope: float) -> LineExtrema:
        """Max and min of ``R(u) - slope*u`` on ``[u_a, u_b]``, found numerically.

        A dense grid locates every local extremum, each of which is then polished by
        bounded Brent search; the ends of the interval are always candidates. When
        :meth:`slope_bound` gives a bound ``L`` the result is certified: the max and
        min are raised and lowered by what ``|R'| <= L`` lets ``R`` hide between
        samples (:func:`certified_extrema`), so the lines provably bound R.

        Parameters
        ----------
        u_a, u_b : float
            Interval ends [m/s], ``u_a < u_b``.
        slope : float
            Slope of the lines [N s/m].
        """
        self.check_interval(u_a, u_b)
        u = np.linspace(u_a, u_b, _SEARCH_POINTS)
        g = self(u) - slope * u
        candidates = [u_a, u_b]
        interior = np.arange(1, len(u) - 1)
        for sign in (1.0, -1.0):
            s = sign * g
            peaks = interior[(s[1:-1] >= s[:-2]) & (s[1:-1] >= s[2:])]
            # polish the few best local extrema; the rest cannot win
            for k in peaks[np.argsort(s[peaks])[::-1][:8]]:
                res = optimize.minimize_scalar(
                    lambda x, sign=sign: -sign * (float(self(x)) - slope * x),
                    bounds=(u[k - 1], u[k + 1]),
                    method="bounded",
                    options={"xatol": 1e-12 * max(1.0, abs(u[k]))},
                )
                candidates += [u[k], float(res.x)]
        bound = self.slope_bound(u_a, u_b)
        if bound is None:
            return _extrema_from_candidates(self, slope, candidates)
        return certified_extrema(self, u_a, u_b, slope, bound,
                                 np.concatenate([u, np.asarray(candidates, dtype=float)]))


# points of the sampled search of ResistanceCurve.line_extrema
_SEARCH_POINTS = 2049
# certified_extrema: refine until the bound is within this fraction of the force band
# of the interval (or of the force scale, for a straight curve) of the best sample ...
_CERTIFY_RTOL = 1e-3
_CERTIFY_FLOOR = 1e-12
# ... or until this many extra evaluations of R have been spent (then the margin is
# wider, never wrong)
_CERTIFY_BUDGET = 60_000
# cells a loose cell is cut into per round
_CERTIFY_SPLIT = 8


def _envelope(g, h, p, q, upper):
    """Bound of ``g`` on each cell ``[u_i, u_i + h_i]`` from its end values, when
    ``-q <= g' <= p`` (``docs/ts_model.md`` §4).

    Above: ``g(u_i + x) <= f(x) = min(g_i + p x, g_{i+1} + q (h - x))``, a concave
    function whose max over ``[0, h]`` lies at an end or where the two lines cross;
    below, the same with ``max(g_i - q x, g_{i+1} - p (h - x))``.
    """
    g0, g1 = g[:-1], g[1:]
    total = p + q
    if total > 0.0:
        cross = (g1 - g0 + q * h) / total if upper else (g0 - g1 + p * h) / total
        xs = (np.zeros_like(h), h, np.clip(cross, 0.0, h))
    else:  # L = 0: R constant, g' = -slope exactly
        xs = (np.zeros_like(h), h)
    if upper:
        return np.max([np.minimum(g0 + p * x, g1 + q * (h - x)) for x in xs], axis=0)
    return np.min([np.maximum(g0 - q * x, g1 - p * (h - x)) for x in xs], axis=0)


def certified_extrema(curve, u_a: float, u_b: float, slope: float, bound: float,
                      samples) -> LineExtrema:
    """Certified max and min of ``g(u) = R(u) - slope*u`` on ``[u_a, u_b]`` [N].

    Parameters
    ----------
    curve : ResistanceCurve
        ``R(u)`` [N].
    u_a, u_b : float
        The interval [m/s].
    slope : float
        ``slope`` [N s/m] of the lines.
    bound : float
        ``L >= |dR/du|`` [N s/m] on the interval (a Lipschitz constant of R).
    samples : array_like
        Speeds [m/s] where R is evaluated first (the ends are added).

    Returns
    -------
    LineExtrema
        ``max`` and ``min`` bound ``g`` on the whole interval, including between
        samples; ``argmax`` and ``argmin`` are the best samples.

    Raises
    ------
    ParameterError
        If two samples show a difference quotient of R above ``bound``: the bound is
        wrong, and nothing could be certified with it.

    Notes
    -----
    With ``|R'| <= L`` the rate of ``g`` lies in ``[-(L + slope), L - slope]``, so on a
    cell of width ``h`` between samples ``g_i, g_{i+1}`` the envelope of
    :func:`_envelope` exceeds ``max(g_i, g_{i+1})`` by at most ``(h/2)(L + |slope|)``,
    and by exactly ``(g_{i+1} - g_i + (L + slope) h)(L - slope)/(2L)`` above ``g_i``.
    Cells whose envelope could beat the best sample by more than ``_CERTIFY_RTOL`` of
    the force band are cut into ``_CERTIFY_SPLIT`` (8; one vectorised evaluation of R
    per round) until none is left or the next round would pass ``_CERTIFY_BUDGET``
    evaluations; the bound is the largest
    envelope left, widened by a rounding term of ``16 eps`` times the largest
    ``|R| + |slope u|`` seen. ``docs/ts_model.md`` §4 derives this.
    """
    L = float(bound)
    p, q = L - slope, L + slope  # g' <= p, -g' <= q
    u = np.unique(np.clip(np.concatenate([[u_a, u_b], np.asarray(samples, dtype=float)]),
                          u_a, u_b))
    r = np.asarray(curve(u), dtype=float)
    spent = 0
    out = []
    for upper in (True, False):
        while True:
            h = np.diff(u)
            # a rise beyond L h (and its rounding) disproves the bound
            excess = np.abs(np.diff(r)) - L * h * (1.0 + 1e-9) - 4.0 * np.finfo(float).eps * (
                np.abs(r[:-1]) + np.abs(r[1:]))
            k = int(np.argmax(excess))
            if excess[k] > 0.0:
                quotient = abs(float(r[k + 1] - r[k])) / float(h[k])
                raise ParameterError(
                    f"derivative_bound {L!r} N s/m is not a bound on |dR/du|: R rises by "
                    f"{float(r[k + 1] - r[k])!r} N from u = {float(u[k])!r} to "
                    f"{float(u[k + 1])!r} m/s, a slope of {quotient!r} N s/m"
                )
            g = r - slope * u
            env = _envelope(g, h, p, q, upper)
            best = float(np.max(g)) if upper else float(np.min(g))
            scale = float(np.max(np.abs(r)) + abs(slope) * max(abs(u_a), abs(u_b)))
            band = float(np.max(g) - np.min(g))
            target = _CERTIFY_RTOL * max(band, _CERTIFY_FLOOR * scale)
            loose = (env > best + target) if upper else (env < best - target)
            cells = np.flatnonzero(loose & (h > 4e-16 * np.maximum(1.0, np.abs(u[:-1]))))
            if cells.size == 0 or spent + cells.size * (_CERTIFY_SPLIT - 1) > _CERTIFY_BUDGET:
                break
            # each loose cell into _CERTIFY_SPLIT: fewer rounds of calls to R, whose
            # fixed cost per call (a hull's formula) outweighs a few more points
            parts = np.arange(1, _CERTIFY_SPLIT) / _CERTIFY_SPLIT
            mid = (u[cells, None] + h[cells, None] * parts).ravel()
            spent += mid.size
            r_mid = np.asarray(curve(mid), dtype=float)
            order = np.argsort(np.concatenate([u, mid]), kind="stable")
            u = np.concatenate([u, mid])[order]
            r = np.concatenate([r, r_mid])[order]
        rounding = 16.0 * np.finfo(float).eps * scale
        i = int(np.argmax(g) if upper else np.argmin(g))
        value = float(np.max(env)) + rounding if upper else float(np.min(env)) - rounding
        value = max(value, float(g[i])) if upper else min(value, float(g[i]))
        out += [float(u[i]), value]
    return LineExtrema(*out)


def _power_law_check(coefficient, exponent):
    c = check_positive("coefficient", coefficient)
    n = check_positive("exponent", exponent)
    return c, n


@dataclass(frozen=True)
class PowerLaw(ResistanceCurve):
    """Power-law resistance ``R(u) = coefficient * |u|**(exponent-1) * u`` [N].

    Parameters
    ----------
    coefficient : float
        ``d`` of eq. (1.2) [N s**exponent / m**exponent]; must be > 0.
    exponent : float
        ``l`` of eq. (1.2) [-]; any value > 0. 2 is the classical quadratic hull
        resistance; higher or lower values model other sea states.

    Notes
    -----
    The form ``|u|**(l-1)*u`` makes R odd, so astern speeds (u < 0) are resisted too.
    For u >= 0 it is eq. (1.2) of Mielewczyk (2013).
    """

    coefficient: float
    exponent: float

    def __post_init__(self):
        c, n = _power_law_check(self.coefficient, self.exponent)
        object.__setattr__(self, "coefficient", c)
        object.__setattr__(self, "exponent", n)

    def __call__(self, u):
        """Resistance ``d sign(u) |u|**l`` [N] at speeds ``u`` [m/s]."""
        u = check_real("u", u)  # a bool, text or masked entry is not a speed
        # sign(u)*|u|**l, not |u|**(l-1)*u: the latter is inf*0 = nan at u = 0 when l < 1
        return self.coefficient * np.sign(u) * np.abs(u) ** self.exponent

    def derivative(self, u):
        """dR/du ``= l d |u|**(l-1)`` [N s/m], exact (inf at ``u = 0`` when ``l < 1``).

        Parameters
        ----------
        u : float or array_like
            Speeds [m/s], any shape.
        """
        u = check_real("u", u)  # a bool, text or masked entry is not a speed
        with np.errstate(divide="ignore"):
            return self.coefficient * self.exponent * np.abs(u) ** (self.exponent - 1.0)

    @property
    def certified(self) -> bool:
        """True: the extremes of ``R - slope*u`` are among closed-form candidates."""
        return True

    @property
    def increasing(self) -> bool:
        """True: coefficient and exponent are > 0."""
        return True

    def touch_speeds(self, slope: float) -> tuple[float, ...]:
        """Speeds [m/s] where dR/du equals ``slope``: ``±(slope/(l d))**(1/(l-1))``, eq. (1.7).

        Parameters
        ----------
        slope : float
            Line slope [N s/m]; no speeds for ``slope <= 0`` or a straight line.
        """
        if self.exponent == 1.0 or slope <= 0:
            return ()
        ys = (slope / (self.exponent * self.coefficient)) ** (1.0 / (self.exponent - 1.0))
        return (ys, -ys)

    def line_extrema(self, u_a, u_b, slope):
        """Max and min of ``R(u) - slope*u`` on ``[u_a, u_b]``, exactly (touch speeds,
        0 and the ends are the candidates).

        Parameters
        ----------
        u_a, u_b : float
            Interval ends [m/s], ``u_a < u_b``.
        slope : float
            Slope of the line [N s/m].
        """
        # R - slope*u is smooth except at u = 0; its stationary points are the touch
        # speeds of eq. (1.7), so the extremes are among those, 0 and the two ends.
        cands = [u_a, u_b] + [y for y in self.touch_speeds(slope) if u_a < y < u_b]
        if u_a < 0.0 < u_b:
            cands.append(0.0)
        return _extrema_from_candidates(self, slope, cands)


@dataclass(frozen=True)
class PolynomialResistance(ResistanceCurve):
    """Odd polynomial resistance ``R(u) = sum_k c_k |u|**(k-1) * u``, k = 1, 2, ... [N].

    The form of manoeuvring models with linear, quadratic and cubic surge damping,
    ``-X_u u - X_|u|u |u| u - X_uuu u**3`` (e.g. CyberShip II).

    Parameters
    ----------
    coefficients : sequence of float
        ``(c_1, c_2, ...)``: ``c_k`` in [N s^k/m^k], all >= 0 and at least one > 0, so
        that R increases with speed.
    """

    coefficients: tuple[float, ...]

    def __post_init__(self):
        c = check_finite("coefficients", self.coefficients)
        if c.ndim != 1 or len(c) == 0:
            raise ParameterError(
                f"coefficients must be a non-empty list, got {self.coefficients!r}"
            )
        if np.any(c < 0) or not np.any(c > 0):
            raise ParameterError(
                f"coefficients must all be >= 0 with at least one > 0, got {c.tolist()!r}"
            )
        object.__setattr__(self, "coefficients", tuple(float(x) for x in c))

    def __call__(self, u):
        """Resistance R [N] at speeds ``u`` [m/s]."""
        u = check_real("u", u)  # a bool, text or masked entry is not a speed
        a = np.abs(u)
        total = np.zeros_like(a)
        for c in reversed(self.coefficients):  # Horner in |u|
            total = (total + c) * a
        return np.sign(u) * total

    def derivative(self, u):
        """dR/du ``= sum_k k c_k |u|**(k-1)`` [N s/m], exact.

        Parameters
        ----------
        u : float or array_like
            Speeds [m/s], any shape.
        """
        a = np.abs(np.asarray(u, dtype=float))
        total = np.zeros_like(a)
        for k in range(len(self.coefficients), 0, -1):
            total = total * a + k * self.coefficients[k - 1]
        return total

    @property
    def certified(self) -> bool:
        """True: the extremes of ``R - slope*u`` are at the ends, 0 or a bracketed root
        of ``R' = slope``."""
        return True

    @property
    def increasing(self) -> bool:
        """True: every coefficient is >= 0 and one is > 0."""
        return True

    def line_extrema(self, u_a, u_b, slope):
        """Max and min of ``R(u) - slope*u`` on ``[u_a, u_b]``, exactly (the roots of
        ``R'(u) = slope``, 0 and the ends are the candidates).

        Parameters
        ----------
        u_a, u_b : float
            Interval ends [m/s], ``u_a < u_b``.
        slope : float
            Slope of the line [N s/m].
        """
        # dR/du = sum k c_k |u|**(k-1) never decreases in |u| (all c_k >= 0), so
        # R'(u) = slope has at most one root on each side of zero: bracket it and
        # find it by Brent's method (polynomial root finders are ill-conditioned when
        # a top coefficient is negligible)
        cands = [u_a, u_b, 0.0] if u_a < 0.0 < u_b else [u_a, u_b]
        for lo, hi, sign in ((max(u_a, 0.0), u_b, 1.0), (max(-u_b, 0.0), -u_a, -1.0)):
            if hi <= lo:
                continue
            f_lo = float(self.derivative(lo)) - slope
            f_hi = float(self.derivative(hi)) - slope
            if f_lo < 0.0 < f_hi:
                root = optimize.brentq(lambda x: float(self.derivative(x)) - slope, lo, hi,
                                       xtol=1e-15 * max(1.0, hi), rtol=4 * np.finfo(float).eps)
                cands.append(sign * root)
        return _extrema_from_candidates(self, slope, cands)


@dataclass(frozen=True, eq=False)
class TabulatedResistance(ResistanceCurve):
    """Resistance from tabulated points, joined by a monotone PCHIP interpolant.

    Parameters
    ----------
    speed : array_like
        Speeds [m/s], strictly increasing, at least 3 points.
    force : array_like
        Resistance [N] at those speeds, strictly increasing (a resistance that fell
        with speed would give the surge equation several equilibria).

    Notes
    -----
    PCHIP (Fritsch-Carlson) keeps the interpolant monotone between the points and adds
    no overshoot, so humps in measured curves are followed, not invented. The curve is
    defined on ``[speed[0], speed[-1]]`` only; evaluating outside raises
    :class:`~fuzzyship.errors.DomainError` rather than extrapolating.
    """

    speed: np.ndarray
    force: np.ndarray
    _pchip: interpolate.PchipInterpolator = field(init=False, repr=False)

    def __post_init__(self):
        # copies: the arrays are made read-only below, and must not be the caller's
        u = check_finite("speed", self.speed).copy()
        r = check_finite("force", self.force).copy()
        if u.ndim != 1 or r.ndim != 1 or u.shape != r.shape:
            raise ParameterError(
                f"speed and force must be 1-D arrays of equal length, got shapes "
                f"{u.shape} and {r.shape}"
            )
        if len(u) < 3:
            raise ParameterError(
                f"a resistance table needs at least 3 points, got {len(u)} (speed={u.tolist()})"
            )
        check_increasing("speed", u)
        check_increasing("force", r)
        u.flags.writeable = False
        r.flags.writeable = False
        object.__setattr__(self, "speed", u)
        object.__setattr__(self, "force", r)
        pchip = interpolate.PchipInterpolator(u, r, extrapolate=False)
        object.__setattr__(self, "_pchip", pchip)
        # for line_extrema, once: the derivative's pieces, and plain arrays, since
        # scipy's x and c properties cost more than its work
        object.__setattr__(self, "_slope_coefficients", np.asarray(pchip.derivative().c))
        object.__setattr__(self, "_knots", np.asarray(pchip.x))
        object.__setattr__(self, "domain", (float(u[0]), float(u[-1])))

    def __eq__(self, other):
        return (
            isinstance(other, TabulatedResistance)
            and np.array_equal(self.speed, other.speed)
            and np.array_equal(self.force, other.force)
        )

    def __hash__(self):
        return hash((self.speed.tobytes(), self.force.tobytes()))

    def __repr__(self):
        return f"TabulatedResistance(speed={self.speed.tolist()}, force={self.force.tolist()})"

    def _checked(self, u):
        u = check_real("u", u)  # a bool, text or masked entry is not a speed
        lo, hi = self.domain
        # two reductions, not two masks: NaN passes, as the PCHIP gives NaN for it
        if u.size and (u.min() < lo or u.max() > hi):
            bad = u[(u < lo) | (u > hi)].ravel()[0]
            raise DomainError(
                f"speed {float(bad)!r} m/s is outside the table's range [{lo!r}, {hi!r}] m/s; "
                "tables are not extrapolated"
            )
        return u

    def __call__(self, u):
        """Resistance R [N] at speeds ``u`` [m/s] (PCHIP through the table)."""
        return self._pchip(self._checked(u))

    @property
    def pieces(self) -> tuple[np.ndarray, np.ndarray]:
        """The interpolant's cubics: ``(speed, c)`` with ``c`` of shape ``(4, n - 1)``;
        on ``speed[i] <= u <= speed[i + 1]``, ``R = sum_k c[k, i] (u - speed[i])**(3-k)``
        [N] (scipy's ``PPoly`` convention)."""
        c = self._pchip.c.copy()
        c.flags.writeable = False
        return self.speed, c

    def derivative(self, u):
        """dR/du [N s/m] of the PCHIP interpolant, exact.

        Parameters
        ----------
        u : float or array_like
            Speeds [m/s], any shape.
        """
        return self._pchip(self._checked(u), 1)

    @property
    def certified(self) -> bool:
        """True: the extremes of ``R - slope*u`` are at knots or at the exact roots of
        each piece's quadratic derivative."""
        return True

    @property
    def increasing(self) -> bool:
        """True: the values increase strictly and PCHIP keeps that between them."""
        return True

    def line_extrema(self, u_a, u_b, slope):
        """Max and min of ``R(u) - slope*u`` on ``[u_a, u_b]``, exactly (stationary
        points of each cubic piece and the ends are the candidates).

        Parameters
        ----------
        u_a, u_b : float
            Interval ends [m/s], ``u_a < u_b``.
        slope : float
            Slope of the line [N s/m].
        """
        # On each cubic piece the stationary points of R - slope*u are roots of a
        # quadratic; PPoly finds them exactly.
        self.check_interval(u_a, u_b)
        x = self._knots
        # only the pieces that overlap (u_a, u_b): the partitioner calls this for every
        # trial interval, and each piece's roots do not depend on the others
        i0 = max(int(np.searchsorted(x, u_a, side="right")) - 1, 0)
        i1 = min(int(np.searchsorted(x, u_b, side="left")), x.size - 1)
        coeffs = self._slope_coefficients[:, i0:i1].copy()
        coeffs[-1] -= slope
        roots = interpolate.PPoly.construct_fast(coeffs, x[i0:i1 + 1], extrapolate=False).roots(
            extrapolate=False)
        roots = roots[np.isfinite(roots) & (roots > u_a) & (roots < u_b)]
        knots = self.speed[(self.speed > u_a) & (self.speed < u_b)]
        return _extrema_from_candidates(self, slope, np.concatenate([[u_a, u_b], roots, knots]))


@dataclass(frozen=True)
class CallableResistance(ResistanceCurve):
    """Any user function ``R(u)`` [N] of speed [m/s], made vectorised and checked.

    Parameters
    ----------
    function : callable
        ``R(u)`` [N]; vectorised over arrays, or scalar-only (then called per point).
    domain : (float, float), optional
        Speeds [m/s] on which R is defined (default: all).
    derivative_bound : float or callable, optional
        A bound ``L >= |dR/du|`` [N s/m] (a Lipschitz constant of R): a number for the
        whole domain, or a function ``(u_a, u_b) -> L`` for an interval. With it the
        supporting lines are certified between the samples of the line search
        (:func:`certified_extrema`, ``docs/ts_model.md`` §4) and :attr:`certified` is
        True. Without it they are only checked at those samples: a feature of R
        narrower than their spacing can go unseen, and :attr:`certified` is False.

    Raises
    ------
    ParameterError
        For a ``function`` that is not callable or a ``derivative_bound`` that is
        neither a finite number > 0 nor callable; later, when a line search finds R
        rising faster than the bound between two samples.
    """

    function: Callable
    domain: tuple[float, float] = (-math.inf, math.inf)
    derivative_bound: float | Callable | None = None

    def __post_init__(self):
        if not callable(self.function):
            raise ParameterError(f"resistance must be callable, got {self.function!r}")
        bound = self.derivative_bound
        if bound is not None and not callable(bound):
            object.__setattr__(self, "derivative_bound",
                               check_positive("derivative_bound", bound))

    @property
    def certified(self) -> bool:
        """True when a :attr:`derivative_bound` certifies the line search."""
        return self.derivative_bound is not None

    def slope_bound(self, u_a: float, u_b: float) -> float | None:
        """:attr:`derivative_bound` [N s/m] on ``[u_a, u_b]`` (None without one).

        Parameters
        ----------
        u_a, u_b : float
            Interval ends [m/s].
        """
        bound = self.derivative_bound
        if bound is None or not callable(bound):
            return bound
        value = bound(float(u_a), float(u_b))
        try:
            return check_positive(f"derivative_bound({u_a!r}, {u_b!r})", value)
        except ParameterError:
            if isinstance(value, (int, float, np.integer, np.floating)) and value == 0:
                return 0.0  # R constant there: allowed
            raise

    def __call__(self, u):
        """Resistance R [N] at speeds ``u`` [m/s]: the wrapped function, checked."""
        u = check_real("u", u)  # a bool, text or masked entry is not a speed
        try:
            r = np.asarray(self.function(u), dtype=float)
            if r.shape != u.shape:
                raise ValueError
        except (TypeError, ValueError):
            # a scalar-only function (math.exp, if-statements): evaluate point by point
            r = np.array([float(self.function(float(x))) for x in u.ravel()]).reshape(u.shape)
        if not np.all(np.isfinite(r)):
            bad = float(u[~np.isfinite(r)].ravel()[0] if u.ndim else u)
            raise ParameterError(f"resistance function returned a non-finite value at u={bad!r}")
        return r


def as_curve(curve) -> ResistanceCurve:
    """Return ``curve`` as a :class:`ResistanceCurve`; wrap plain callables.

    Parameters
    ----------
    curve : ResistanceCurve or callable
        Resistance R(u) [N] of speed [m/s]; a callable is wrapped in
        :class:`CallableResistance`.

    Returns
    -------
    ResistanceCurve
    """
    if isinstance(curve, ResistanceCurve):
        return curve
    if callable(curve):
        return CallableResistance(curve)
    hint = (" (coefficients of a polynomial R = sum c_k u|u|^(k-1): "
            "fuzzyship.PolynomialResistance((c1, c2, ...)); a table of speeds and "
            "resistances: fuzzyship.TabulatedResistance(speeds, resistances))"
            if isinstance(curve, (tuple, list, np.ndarray)) else "")
    raise ParameterError(
        f"curve must be a ResistanceCurve (PowerLaw, PolynomialResistance, "
        f"TabulatedResistance, HoltropMennen, Ittc57, CallableResistance) or a callable "
        f"R(u), got {curve!r}{hint}"
    )


@dataclass(frozen=True)
class PowerLawFit:
    """Result of :func:`fit_power_law`.

    Attributes
    ----------
    coefficient : float
        ``d`` of ``R = d u**l`` [N s^l/m^l].
    exponent : float
        ``l`` [-].
    residual : float
        Root-mean-square force residual [N].
    relative_residual : float
        ``residual`` / rms(force) [-].
    """

    coefficient: float  # [N s^l / m^l]
    exponent: float  # [-]
    residual: float  # root-mean-square force residual [N]
    relative_residual: float  # residual / rms(force) [-]

    @property
    def curve(self) -> PowerLaw:
        """The fitted :class:`PowerLaw`."""
        return PowerLaw(self.coefficient, self.exponent)


def fit_power_law(speed, force) -> PowerLawFit:
    """Least-squares fit of ``R = coefficient * u**exponent`` to points with u, R > 0.

    A straight-line fit in log-log coordinates gives the start; a non-linear least
    squares fit on the force itself [N] then refines it, so the residual is in newtons.

    Parameters
    ----------
    speed : array_like
        Speeds [m/s], all > 0, at least 2 distinct values.
    force : array_like
        Resistance [N] at those speeds, all > 0.
    """
    u = check_finite("speed", speed).ravel()
    r = check_finite("force", force).ravel()
    if u.shape != r.shape or len(u) < 2:
        raise ParameterError(
            f"speed and force need equal lengths >= 2, got {len(u)} and {len(r)}"
        )
    for name, arr in (("speed", u), ("force", r)):
        if np.any(arr <= 0):
            k = int(np.argmax(arr <= 0))
            raise ParameterError(
                f"fit_power_law needs {name} > 0 at every point, "
                f"got {name}[{k}] = {float(arr[k])!r}"
            )
    if np.ptp(u) == 0:
        raise ParameterError(f"speed needs at least 2 distinct values, got {u.tolist()}")
    n0, logc0 = np.polyfit(np.log(u), np.log(r), 1)
    scale = float(np.sqrt(np.mean(r**2)))

    def residuals(p):
        return (p[0] * np.exp(logc0) * u ** p[1] - r) / scale

    sol = optimize.least_squares(residuals, x0=[1.0, n0], method="lm", xtol=1e-14, ftol=1e-14)
    c, n = float(sol.x[0] * np.exp(logc0)), float(sol.x[1])
    rms = float(np.sqrt(np.mean((c * u**n - r) ** 2)))
    return PowerLawFit(c, n, rms, rms / scale)
