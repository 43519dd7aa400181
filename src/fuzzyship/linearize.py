"""Secant and parallel tangent of a resistance curve on a speed interval.

On ``[u_a, u_b]`` the arc of R(u) is replaced by two parallel lines of slope ``a``
(Mielewczyk 2013, Sect. 1, Fig. 1.1):

* the secant through the end points, ``Sc = a*u + b``, eqs. (1.3)-(1.5);
* the tangent of the same slope, ``St = a*u + B``, touching R at ``Ys``, eqs. (1.6)-(1.9).

For any curve the two *supporting lines* of slope ``a`` are
``upper = max(R(u) - a*u)`` and ``lower = min(R(u) - a*u)`` over the interval; for a
convex curve they are the secant and the tangent, for a concave one they swap.
Replacing R by them in ``m du/dt = F - R(u)`` gives the two linear models whose
solutions bracket the true speed, eqs. (1.10)-(1.11), and their gap (1.17),
:meth:`Linearization.band`, is known before anything is simulated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .api import callable_module
from .curves import PowerLaw, as_curve
from .errors import ParameterError, check_finite, check_positive, check_real

__all__ = ["Linearization", "linearize", "exponential_band"]


def exponential_band(t, gap, rate, t0=0.0, mass=1.0):
    """``gap/rate * (1 - exp(-rate*(t - t0)/mass))``: eq. (1.17) with a mass.

    Parameters
    ----------
    t : array_like
        Times [s], each >= ``t0``.
    gap : float
        Force gap between the upper and lower resistance lines [N].
    rate : float
        Slope of the resistance lines [N s/m]; any sign, 0 gives ``gap*(t-t0)/mass``.
    t0 : float
        Time at which both bounds start from the same speed [s].
    mass : float
        Surge mass including added mass [kg]; 1 reproduces the paper's unit mass.
    """
    t = check_finite("t", t)
    if np.any(t < t0):
        raise ParameterError(f"t must be >= t0 = {t0!r}, got min(t) = {float(np.min(t))!r}")
    x = (t - t0) / mass
    if rate == 0.0:
        return gap * x
    return gap / rate * -np.expm1(-rate * x)


@dataclass(frozen=True)
class Linearization:
    """The secant/tangent pair of a curve on ``[u_a, u_b]``; build it with :func:`linearize`.

    Attributes
    ----------
    u_a, u_b : float
        Interval ends [m/s].
    slope : float
        Common slope ``a`` of both lines [N s/m], eq. (1.4).
    secant_intercept : float
        ``b`` [N], eq. (1.5): the line through (u_a, R(u_a)) and (u_b, R(u_b)).
    tangent_intercept : float
        ``B`` [N], eq. (1.9): the parallel line touching R at :attr:`touch_point`.
    touch_point : float
        ``Ys`` [m/s], eq. (1.7).
    upper_intercept, lower_intercept : float
        Intercepts [N] of the two lines of slope ``a`` that bound R on the interval,
        ``lower + a*u <= R(u) <= upper + a*u``.
    """

    u_a: float
    u_b: float
    slope: float
    secant_intercept: float
    tangent_intercept: float
    touch_point: float
    upper_intercept: float
    lower_intercept: float

    @property
    def midline_intercept(self) -> float:
        """Intercept [N] of the line midway between the bounds: the best uniform
        (minimax) linear fit of a convex curve (``docs/ts_model.md`` §1)."""
        return 0.5 * (self.upper_intercept + self.lower_intercept)

    @property
    def force_band(self) -> float:
        """``upper - lower`` [N]: the vertical gap between the bounding lines."""
        return self.upper_intercept - self.lower_intercept

    @property
    def speed_band(self) -> float:
        """``(upper - lower)/a`` [m/s]: the limit of the speed band (1.17) as t -> inf."""
        return self.force_band / self.slope

    def band(self, t, t0: float = 0.0, mass: float = 1.0):
        """Gap ``2Δ = Y - y`` [m/s] between the bounding solutions at times ``t`` [s].

        Eq. (1.17) with a mass ``m`` [kg]: ``(b - B)/a * (1 - exp(-a (t - t0) / m))``.

        Parameters
        ----------
        t : float or array_like
            Times [s], each >= ``t0``.
        t0 : float
            Time [s] at which both bounds start from the same speed.
        mass : float
            Surge mass ``m`` [kg] including added mass; 1 is the paper's unit mass.
        """
        mass = check_positive("mass", mass)
        return exponential_band(t, self.force_band, self.slope, t0, mass)

    def secant(self, u):
        """Secant line ``a*u + b`` [N] at speeds ``u`` [m/s]."""
        return self.slope * check_real("u", u) + self.secant_intercept

    def tangent(self, u):
        """Tangent line ``a*u + B`` [N] at speeds ``u`` [m/s]."""
        return self.slope * check_real("u", u) + self.tangent_intercept

    def upper(self, u):
        """Upper bounding line [N] at speeds ``u`` [m/s]."""
        return self.slope * check_real("u", u) + self.upper_intercept

    def lower(self, u):
        """Lower bounding line [N] at speeds ``u`` [m/s]."""
        return self.slope * check_real("u", u) + self.lower_intercept

    def midline(self, u):
        """Midline ``a*u + (upper + lower)/2`` [N] at speeds ``u`` [m/s]."""
        return self.slope * check_real("u", u) + self.midline_intercept


def _check_interval(u_a, u_b) -> tuple[float, float]:
    if (isinstance(u_a, float) and isinstance(u_b, float) and math.isfinite(u_a)
            and math.isfinite(u_b)):
        # the partitioner's bisection calls this half a million times for a fine
        # tolerance; numpy's checks would be most of its time
        a, b = float(u_a), float(u_b)
    else:
        a = float(check_finite("u_a", u_a))
        b = float(check_finite("u_b", u_b))
    if not a < b:
        raise ParameterError(f"u_a must be < u_b, got u_a={u_a!r} and u_b={u_b!r} [m/s]")
    return a, b


def _power_law_closed_form(curve: PowerLaw, u_a: float, u_b: float) -> Linearization:
    """Eqs. (1.4), (1.5), (1.7) and (1.9) for ``0 <= u_a < u_b``."""
    d, ell = curve.coefficient, curve.exponent  # the paper's d and l
    try:
        a = (d * u_b**ell - d * u_a**ell) / (u_b - u_a)  # (1.4)
    except OverflowError:  # Python floats raise rather than return inf
        a = math.inf
    if not (math.isfinite(a) and a > 0.0):
        raise ParameterError(
            f"the secant slope of R on [{u_a!r}, {u_b!r}] m/s is {a!r} N s/m: R(u) "
            "under- or overflows there; choose speeds of a floating-point friendly size"
        )
    b = d * u_a**ell - a * u_a  # (1.5)
    if ell == 1.0:  # a straight line is its own secant and tangent
        return Linearization(u_a, u_b, a, b, b, u_a, b, b)
    try:
        ys = (a / (ell * d)) ** (1.0 / (ell - 1.0))  # (1.7)
    except OverflowError:
        ys = math.inf
    if not u_a <= ys <= u_b:
        # (1.7) amplifies the rounding of a by 1/|l - 1| (l -> 1, or a tiny interval);
        # Ys lies inside mathematically, so R is straight here to rounding
        return Linearization(u_a, u_b, a, b, b, u_a, b, b)
    big_b = d * ys**ell * (1.0 - ell)  # (1.9)
    upper, lower = (b, big_b) if ell > 1.0 else (big_b, b)
    return Linearization(u_a, u_b, a, b, big_b, ys, upper, lower)


def linearize(curve, u_a: float, u_b: float) -> Linearization:
    """Secant, parallel tangent and supporting lines of ``curve`` on ``[u_a, u_b]``.

    Parameters
    ----------
    curve : ResistanceCurve or callable
        Resistance R(u) [N] of speed [m/s]; a plain callable is wrapped.
    u_a, u_b : float
        Interval ends [m/s], ``u_a < u_b``.

    Returns
    -------
    Linearization
        Immutable; see its attributes for the paper's a, b, B and Ys.

    Notes
    -----
    For a :class:`~fuzzyship.curves.PowerLaw` on ``u_a >= 0`` the closed forms
    (1.4), (1.5), (1.7) and (1.9) are used. Otherwise the supporting lines come from the
    extremes of ``R(u) - a*u`` (exact for power laws across zero and for tables, a
    polished numerical search for callables). The *tangent* is then the supporting line
    farther from the secant, touching R at an interior point.

    Raises
    ------
    ParameterError
        If ``u_a >= u_b``, either is not finite, or R does not increase over the
        interval (a secant slope <= 0 would give no finite band).
    """
    u_a, u_b = _check_interval(u_a, u_b)
    curve = as_curve(curve)
    curve.check_interval(u_a, u_b)
    if isinstance(curve, PowerLaw) and u_a >= 0.0:
        return _power_law_closed_form(curve, u_a, u_b)

    r_a, r_b = (float(x) for x in curve(np.array([u_a, u_b])))
    a = (r_b - r_a) / (u_b - u_a)  # (1.4) for any curve
    if not (math.isfinite(a) and a > 0.0):
        raise ParameterError(
            f"R(u) must increase over [{u_a!r}, {u_b!r}] m/s, but its secant slope is {a!r} N s/m"
        )
    b = r_a - a * u_a  # (1.5)
    ext = curve.line_extrema(u_a, u_b, a)
    upper = max(ext.max, b)
    lower = min(ext.min, b)
    if upper - b > b - lower:  # concave side dominates: the tangent lies above
        big_b, ys = upper, ext.argmax
    else:
        big_b, ys = lower, ext.argmin
    if upper - lower <= 1e-14 * max(abs(r_a), abs(r_b), 1.0):  # a straight line
        upper = lower = big_b = b
        ys = u_a
    return Linearization(u_a, u_b, a, b, big_b, ys, upper, lower)


callable_module(__name__, linearize)  # fs.linearize(...) and fs.linearize.<name> both work (api.py)
