"""Bounding solutions of the linearized surge equations, eqs. (1.10)-(1.17).

Replacing R(u) in ``m du/dt = T(t) - R(u)`` by the two parallel lines of
:mod:`fuzzyship.linearize` gives two linear equations,

* ``m dy/dt = T(t) - a*y - b_hi``  (upper resistance line, eq. 1.10: the *lower* speed),
* ``m dY/dt = T(t) - a*Y - b_lo``  (lower resistance line, eq. 1.11: the *upper* speed),

whose solutions bracket the true speed u by the comparison principle while each stays
where its line bounds R (for a convex R, ``b_hi`` is the secant's ``b`` and ``b_lo``
the tangent's ``B``); both start from ``y(t0) = Y(t0) = u0``. The names are those of
:func:`fuzzyship.simulate.simulate`: ``thrust`` is the net surge force T(t) [N] (the
paper's F), ``u0`` the initial speed [m/s], and ``result.exits`` lists the bounds that
left the speed range. Each bound is solved

* in closed form when T is a polynomial: ``y = d*exp(-a t/m) + Q(t)`` with the
  particular solution ``Q = sum_k (-m)**k D**k (T - b) / a**(k+1)`` and the constant
  ``d`` of eqs. (1.14)-(1.15), found from ``y(t0) = u0``;
* numerically for any callable T, by :mod:`fuzzyship.engine` (the integrator of
  :func:`~fuzzyship.simulate.simulate`) on a one-rule blend table of the line
  (:meth:`~fuzzyship.blend.BlendTable.line`), with dense output.

The thrust is a :class:`numpy.polynomial.Polynomial` (closed form), a number (a
constant force) or a callable ``T(t)`` of time [s]. A bare array is refused: here it
could only mean polynomial coefficients, while :func:`~fuzzyship.simulate.simulate`
reads the same array as samples over ``t``; write ``Polynomial([1, 0, 1])`` for
``1 + t**2``, and simulate sampled programmes with :func:`~fuzzyship.simulate.simulate`.

With a partition of the speed range into sub-intervals (the paper's eq. 2.10) each
bound uses the lines of the sub-interval it is in and switches to the neighbour's
lines at its *own* crossing time, found as an event: in closed form by bracketing the
roots of the exponential polynomial ``y(t) - level`` between the roots of its
derivatives (so no crossing is missed), numerically as the engine's exit from the
sub-interval (the step cut where its continuous extension crosses the level). A bound
that leaves the whole range is reported (``result.exits`` and a
:class:`~fuzzyship.errors.DomainWarning`); it is continued only on request.

Functions do the work (:func:`as_thrust`, :func:`particular_solution`,
:func:`integration_constant`, :func:`linear_solution`, :func:`track_bounds`,
:func:`subinterval_bounds`, :func:`bounding_solutions`); :class:`LinearSolution`,
:class:`Segment` and :class:`BoundsResult` are thin immutable records of what they
computed; exits are :class:`fuzzyship.errors.DomainExit` records, as in
:func:`fuzzyship.simulate.simulate`.

The earlier names (``forcing=``, ``initial_speed=``, ``y0=``, :func:`as_forcing`,
``BoundsResult.lower_exits`` and ``upper_exits``) still work in this release and emit a
:class:`DeprecationWarning` naming their replacement.
"""

from __future__ import annotations

import functools
import math
import numbers
import pickle
import sys
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.polynomial import Polynomial
from scipy import optimize

from .blend import NOMINAL, BlendTable
from .curves import as_curve
from .engine import MAX_STEPS, OUT_ALL, RESULT_FIELDS, first_trial_step
from .errors import (
    DomainError,
    DomainExit,
    DomainWarning,
    FuzzyshipError,
    ParameterError,
    check_finite,
    check_increasing,
    check_positive,
    check_real,
    join,
)
from .linearize import Linearization, linearize
from .programme import callable_name, check_stateless, python_drive
from .simulate import checked_force, raised_error, run_lines
from .uncertainty import parameter_rows

__all__ = [
    "LinearSolution",
    "EngineSolution",
    "Segment",
    "BoundsResult",
    "as_thrust",
    "particular_solution",
    "integration_constant",
    "linear_solution",
    "bounding_solutions",
    "subinterval_bounds",
    "track_bounds",
]

METHODS = ("auto", "closed", "numerical")
BOUNDS = ("lower", "upper")
#: Most segments one bound may have before tracking gives up (guards against chatter).
MAX_SEGMENTS = 10_000
_XTOL = 1e-15  # absolute time tolerance of the root finders [s]


# -- deprecated names -----------------------------------------------------------------


def _stacklevel() -> int:
    """``stacklevel`` that attributes a warning to the first frame outside this module.

    Called by the function that calls :func:`warnings.warn`, so that the warning names
    the user's line however many of this module's functions lie in between.
    """
    frame = sys._getframe(1)
    level = 1
    while frame is not None and frame.f_code.co_filename == __file__:
        frame = frame.f_back
        level += 1
    return level


def _deprecated(message: str) -> None:
    warnings.warn(message, DeprecationWarning, stacklevel=_stacklevel())


def _renamed_arguments(**renames: str):
    """Accept the old keyword ``old=`` of each ``old="new"`` pair, with a DeprecationWarning.

    The value is passed on as ``new=``; giving both names is a TypeError, as giving an
    argument twice is.
    """

    def decorate(func):
        @functools.wraps(func)
        def wrapper(*args, **kwargs):
            for old, new in renames.items():
                if old in kwargs:
                    if new in kwargs:
                        raise TypeError(
                            f"{func.__name__}() got both {old}= (deprecated) and {new}=; "
                            f"give only {new}="
                        )
                    _deprecated(
                        f"{func.__name__}({old}=...) is deprecated and will be removed in "
                        f"the next release; use {new}= (the name fuzzyship.simulate uses)"
                    )
                    kwargs[new] = kwargs.pop(old)
            return func(*args, **kwargs)

        return wrapper

    return decorate


# -- thrust ---------------------------------------------------------------------------


def _describe_sequence(value) -> tuple[str, str]:
    """What a refused sequence is, and its values as coefficients to show (or ``...``)."""
    kind = "an array" if isinstance(value, np.ndarray) else f"a {type(value).__name__}"
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return f"{kind} of {len(value)} items", "[...]"
    if arr.ndim != 1:
        return f"{kind} of shape {arr.shape}", "[...]"
    shown = "[" + ", ".join(f"{x:g}" for x in arr) + "]" if arr.size <= 8 else "[...]"
    return f"{kind} of {arr.size} values", shown


def as_thrust(thrust) -> Polynomial | Callable:
    """Return ``thrust`` as a :class:`~numpy.polynomial.Polynomial` or a callable.

    Parameters
    ----------
    thrust : Polynomial, numpy.poly1d, float or callable
        Net surge force T(t) [N] of time t [s], as ``thrust`` of
        :func:`fuzzyship.simulate.simulate`: a :class:`numpy.polynomial.Polynomial`
        (coefficients in *increasing* powers: ``Polynomial([1, 0, 1])`` is
        ``1 + t**2``, the force of eq. 2.1; solved in closed form), a
        :class:`numpy.poly1d`, a number (a constant force) or any callable
        ``T(t) -> float`` (solved numerically).

    Returns
    -------
    Polynomial or callable
        Polynomials (closed form possible) in the default domain and window.

    Raises
    ------
    ParameterError
        For a bare list, tuple or array. It is not read as polynomial coefficients:
        :func:`~fuzzyship.simulate.simulate` reads the same array as samples over
        ``t``. Wrap coefficients in ``numpy.polynomial.Polynomial([...])``; simulate a
        sampled programme with :func:`~fuzzyship.simulate.simulate`, or pass a callable
        such as ``lambda t: np.interp(t, times, samples)``.
    """
    if isinstance(thrust, Polynomial):
        coef = check_finite("thrust coefficients", thrust.convert().coef)
        return Polynomial(coef)
    if isinstance(thrust, np.poly1d):
        coef = check_finite("thrust coefficients", thrust.coeffs[::-1])
        return Polynomial(coef)
    if callable(thrust):
        return thrust
    if isinstance(thrust, (numbers.Real, np.ndarray)) and not isinstance(thrust, bool) \
            and np.ndim(thrust) == 0:
        return Polynomial(check_finite("thrust", thrust).reshape(1))
    if not isinstance(thrust, (str, bytes)) and (
            isinstance(thrust, (Sequence, np.ndarray)) or np.ndim(thrust) >= 1):
        what, shown = _describe_sequence(thrust)
        raise ParameterError(
            f"thrust must be a numpy.polynomial.Polynomial, a number or a callable T(t) [N], "
            f"got {what}, which fuzzyship.bounds does not guess at. "
            f"Polynomial coefficients must be given as numpy.polynomial.Polynomial({shown}) "
            "(increasing powers: Polynomial([1, 0, 1]) is 1 + t**2); sampled thrust "
            "programmes belong to fuzzyship.simulate.simulate, which reads an array as "
            "samples over t (or pass a callable, e.g. lambda t: np.interp(t, times, samples))"
        )
    raise ParameterError(
        "thrust must be a numpy.polynomial.Polynomial, a number or a callable T(t) [N], "
        f"got {thrust!r}"
    )


def as_forcing(forcing) -> Polynomial | Callable:
    """Deprecated: use :func:`as_thrust`.

    Parameters
    ----------
    forcing : Polynomial, numpy.poly1d, float or callable
        As ``thrust`` of :func:`as_thrust`; a bare sequence is refused there too.

    Returns
    -------
    Polynomial or callable
    """
    _deprecated(
        "fuzzyship.bounds.as_forcing is deprecated and will be removed in the next release; "
        "use fuzzyship.bounds.as_thrust"
    )
    return as_thrust(forcing)


def _force(thrust, t: float) -> float:
    """T(t) [N] as a finite float, checked and its errors named as the engine does."""
    name = callable_name(thrust)
    try:
        value = thrust(t)
    except Exception as exc:  # the user's code: say which callable and when
        raise raised_error(exc, "thrust", name, t) from exc
    return float(checked_force(value, t, (), "thrust", name))


# -- closed form ----------------------------------------------------------------------


def _check_line(slope, intercept, mass):
    a = float(check_finite("slope", slope))
    if not a > 0.0:
        raise ParameterError(f"slope must be > 0 N s/m, got {slope!r}")
    c = float(check_finite("intercept", intercept))
    m = check_positive("mass", mass)
    return a, c, m


def _polynomial_thrust(thrust, what: str) -> Polynomial:
    p = as_thrust(thrust)
    if not isinstance(p, Polynomial):
        raise ParameterError(
            f"{what} needs a polynomial thrust (numpy.polynomial.Polynomial or a number), "
            f"got the callable {thrust!r}"
        )
    return p


@_renamed_arguments(forcing="thrust")
def particular_solution(thrust, slope: float, intercept: float, mass: float = 1.0) -> Polynomial:
    """Polynomial solution Q of ``m Q' + a Q = T - c`` for a polynomial thrust T.

    Parameters
    ----------
    thrust : Polynomial, numpy.poly1d or float
        Net surge force T(t) [N]; see :func:`as_thrust`. (``forcing=`` is a deprecated
        alias.)
    slope : float
        ``a`` of the resistance line [N s/m], > 0.
    intercept : float
        ``c`` of the resistance line [N] (``b`` for eq. 1.10, ``B`` for eq. 1.11).
    mass : float, default 1
        ``m`` [kg]; the paper's unit mass is 1.

    Returns
    -------
    Polynomial
        ``Q(t) = sum_k (-m)**k * D**k (T - c) / a**(k+1)`` [m/s]; the series stops
        after ``deg T`` terms, so Q is exact.

    Notes
    -----
    This is the term ``exp(-a t) Int[F exp(a t)] dt - c/a`` of eqs. (1.12)-(1.13)
    evaluated for a polynomial force ``F = T`` (repeated integration by parts). For
    eq. (2.5), ``T = t**2 + 1`` and ``a*y + b = 5y - 4``:
    ``Q = t (t - 2/5)/5 + 2/125 + 1/5 + 4/5``, eq. (2.7).
    """
    a, c, m = _check_line(slope, intercept, mass)
    rhs = _polynomial_thrust(thrust, "particular_solution") - c
    q = Polynomial([0.0])
    term = rhs
    for k in range(len(rhs.coef)):
        q = q + term * ((-m / a) ** k / a)
        term = term.deriv()
    return q


@_renamed_arguments(forcing="thrust", y0="u0")
def integration_constant(
    thrust, slope: float, intercept: float, t0: float, u0: float, mass: float = 1.0
) -> float:
    """The constant ``d`` of ``y = d exp(-a t/m) + Q(t)`` with ``y(t0) = u0``, eq. (1.14).

    Parameters
    ----------
    thrust, slope, intercept, mass
        As in :func:`particular_solution`.
    t0 : float
        Initial time [s].
    u0 : float
        Initial speed [m/s]. (``y0=`` is a deprecated alias.)

    Returns
    -------
    float
        ``(u0 - Q(t0)) * exp(a t0 / m)`` [m/s]; the paper's d (secant) or D (tangent),
        e.g. ``d = 2.984`` and ``D = 2.534`` of eqs. (2.7)-(2.8).
    """
    q = particular_solution(thrust, slope, intercept, mass)
    a, _, m = _check_line(slope, intercept, mass)
    t0 = float(check_finite("t0", t0))
    u0 = float(check_finite("u0", u0))
    return (u0 - q(t0)) * math.exp(a * t0 / m)


@dataclass(frozen=True)
class LinearSolution:
    """Solution of ``m dy/dt = T(t) - slope*y - intercept`` from ``y(t_start) = y_start``.

    Build it with :func:`linear_solution`. Closed-form solutions (``particular`` set)
    can be evaluated at any time, before ``t_start`` too (the paper's tables do that);
    numerical ones (``ode`` set) only on ``[t_start, t_stop]``.

    Attributes
    ----------
    slope : float
        ``a`` [N s/m].
    intercept : float
        ``c`` [N].
    mass : float
        ``m`` [kg].
    t_start, y_start : float
        Initial time [s] and speed [m/s].
    particular : Polynomial or None
        Particular solution Q [m/s] (closed form).
    ode : EngineSolution or None
        Dense output (numerical): the engine's run.
    t_stop : float
        End of the time span [s] a numerical solution covers (inf for closed form).
    thrust : Polynomial or None
        T(t) [N] of a closed-form solution. With it, speeds are evaluated in a form
        free of the cancellation of ``d exp(-a t/m) + Q(t)`` (:func:`_closed_form_speed`);
        without it, in that form.
    """

    slope: float
    intercept: float
    mass: float
    t_start: float
    y_start: float
    particular: Polynomial | None = None
    ode: object | None = field(default=None, repr=False)
    t_stop: float = math.inf
    thrust: Polynomial | None = field(default=None, repr=False)

    @classmethod
    def closed_form(cls, thrust, slope: float, intercept: float, mass: float,
                    t_start: float, y_start: float) -> LinearSolution:
        """The closed-form solution for a polynomial ``thrust`` [N] (eq. 1.9; a
        Polynomial, numpy.poly1d or number, :func:`as_thrust`), with its particular
        solution (:func:`particular_solution`)."""
        thrust = _polynomial_thrust(thrust, "LinearSolution.closed_form")
        return cls(slope, intercept, mass, t_start, y_start,
                   particular_solution(thrust, slope, intercept, mass), thrust=thrust)

    @functools.cached_property
    def forcing(self) -> Polynomial:
        """``f = (T - c)/m`` [m/s^2] of a closed-form solution with its thrust: ``y' =
        f - (a/m) y``."""
        return (self.thrust - self.intercept) / self.mass

    @functools.cached_property
    def forcing_about_start(self) -> np.ndarray:
        """``f_k`` of ``(T(t_start + tau) - c)/m = sum_k f_k tau**k`` [m/s^(k+2)], for a
        closed-form solution with its thrust (``docs/closed_form.md``)."""
        return np.atleast_1d(self.forcing(Polynomial([self.t_start, 1.0])).coef)

    @property
    def is_closed_form(self) -> bool:
        """True when the bounds come from the paper's closed forms (eq. 1.9), not numerics."""
        return self.particular is not None

    @property
    def rate(self) -> float:
        """``a/m`` [1/s], the decay rate of the homogeneous solution."""
        return self.slope / self.mass

    @property
    def constant(self) -> float | None:
        """The paper's d (or D) [m/s], eqs. (1.14)-(1.15); None for numerical solutions.

        Note that it grows like ``exp(a t0/m)``: the paper's ``D3 = -27520`` of
        eq. (2.28) is one of these.
        """
        if self.particular is None:
            return None
        with np.errstate(over="ignore"):
            growth = np.exp(self.rate * self.t_start)
        return float((self.y_start - self.particular(self.t_start)) * growth)

    def __call__(self, t):
        """Speed y(t) [m/s] at times ``t`` [s]."""
        t = check_real("t", t)
        if self.particular is not None:
            if self.thrust is not None:
                return _closed_form_speed(self, t)
            c = self.y_start - self.particular(self.t_start)
            return c * np.exp(-self.rate * (t - self.t_start)) + self.particular(t)
        slack = 1e-12 * max(1.0, abs(self.t_start), abs(self.t_stop))
        if np.any((t < self.t_start - slack) | (t > self.t_stop + slack)):
            raise DomainError(
                f"this numerical solution covers [{self.t_start!r}, {self.t_stop!r}] s only, "
                f"got t in [{float(np.min(t))!r}, {float(np.max(t))!r}] s"
            )
        if self.ode is None:  # zero-length span
            return np.full(t.shape, self.y_start)
        return self.ode(np.clip(t, self.t_start, self.t_stop))

    def crossings(self, level: float, t_end: float) -> list[tuple[float, int]]:
        """Every time in ``[t_start, t_end]`` [s] where y crosses ``level`` [m/s].

        Closed form only. Returns ``(time, direction)`` pairs, direction +1 upward and
        -1 downward. Between consecutive roots of its derivatives the exponential
        polynomial ``y - level`` is monotone, so each root is bracketed and none is
        missed (touching without crossing is not a crossing).
        """
        if self.particular is None:
            raise ParameterError("crossings() needs a closed-form (polynomial thrust) solution")
        level = float(check_finite("level", level))
        t_end = float(check_finite("t_end", t_end))
        if t_end < self.t_start:
            raise ParameterError(f"t_end must be >= t_start = {self.t_start!r}, got {t_end!r}")
        at_level = abs(self.y_start - level) <= 1e-12 * max(1.0, abs(level))
        return _closed_form_crossings(self, level, self.t_start, t_end, skip_start=at_level)


def _phi(z: np.ndarray, top: int) -> np.ndarray:
    """``phi_n(z) = sum_j z**j / (j + n)!`` for ``n = 0 .. top``, shape ``(top + 1,) +
    z.shape`` (``docs/closed_form.md``).

    For ``z <= 0``: where ``|z| < (n + 1) / 2`` by the series, whose terms then at least
    halve; elsewhere by the recurrence ``phi_n = (phi_(n-1) - 1/(n-1)!) / z`` from
    ``phi_1 = expm1(z)/z``. For ``z > 0``: ``phi_top`` by its series, then downward by
    ``phi_(n-1) = z phi_n + 1/(n-1)!``; both sum positive terms.
    """
    shape = z.shape
    z = np.atleast_1d(z)
    out = np.empty((top + 1,) + z.shape)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        out[0] = np.exp(z)
        for n in range(1, top + 1):
            out[n] = (np.expm1(z) if n == 1 else out[n - 1] - 1.0 / math.factorial(n - 1)) / z
            near = np.abs(z) < 0.5 * (n + 1)
            if np.any(near):
                zs = z[near]
                term = np.full(zs.shape, 1.0 / math.factorial(n))
                total = np.zeros(zs.shape)
                for j in range(60):  # each term at most half the last: 2**-60 left
                    total += term
                    term = term * zs / (j + n + 1)
                out[n][near] = total
        # z > 0 (before the start): the recurrence upward amplifies its rounding by up to
        # 1 + n/z a step; downward from phi_top's series, every term is positive
        ahead = z > 0.0
        if top >= 2 and np.any(ahead):
            zp = z[ahead]
            term = np.full(zp.shape, 1.0 / math.factorial(top))
            phi = np.zeros(zp.shape)
            for j in range(int(2.0 * float(np.max(zp))) + 80):
                # the terms grow while j + top + 1 < z, then at least halve past 2 z
                phi += term
                term = term * zp / (j + top + 1)
                if not np.any(term > 2.0 ** -60 * phi):
                    break
            out[top][ahead] = phi
            for n in range(top, 1, -1):
                phi = zp * phi + 1.0 / math.factorial(n - 1)
                out[n - 1][ahead] = phi
    return out.reshape((top + 1,) + shape)


def _closed_form_speed(sol: LinearSolution, t: np.ndarray) -> np.ndarray:
    """``y(t)`` [m/s] of a closed-form solution as ``y_s exp(-lam tau) + sum_k f_k k!
    tau**(k+1) phi_(k+1)(-lam tau)``, ``tau = t - t_start``, ``lam = a/m`` and
    ``(T(t_start + tau) - c)/m = sum_k f_k tau**k`` (``docs/closed_form.md``).

    The same function as ``d exp(-lam t) + Q(t)``, without its cancellation: where the
    time constant ``1/lam`` is long against ``tau``, ``d`` and ``Q`` are both of the
    order of ``(m/a)**deg T`` and cancel, and their rounding swamps the speed.
    """
    lam = sol.rate
    tau = t - sol.t_start
    f = sol.forcing_about_start
    phi = _phi(-lam * tau, f.size)
    with np.errstate(over="ignore", invalid="ignore"):
        y = sol.y_start * phi[0]
        power = tau.copy()
        for k in range(f.size):
            y = y + f[k] * math.factorial(k) * power * phi[k + 1]
            power = power * tau
    return y


def _closed_form_derivative(sol: LinearSolution, j: int, level: float, slow: bool = False):
    """j-th time derivative of ``y(t) - level`` for a closed-form solution.

    Where the thrust is known, the speed itself (``j = 0``) is :func:`_closed_form_speed`,
    and with ``slow`` (a time constant longer than the span, where ``d exp + Q``
    cancels) so are the derivatives, through the ODE: ``y^(j) = (-lam)^j y + sum_i
    (-lam)^(j-1-i) f^(i)``, ``f = (T - c)/m``. Elsewhere ``d (-lam)^j exp(-lam t) +
    Q^(j)(t)``, whose terms are then small.
    """
    if sol.thrust is not None and (j == 0 or slow):
        lam = sol.rate
        forcing = [sol.forcing]
        for _ in range(j - 1):
            forcing.append(forcing[-1].deriv())

        def derivative(t):
            y = float(_closed_form_speed(sol, np.array(t, dtype=float)))
            value = (-lam) ** j * y
            for i in range(j):
                value += (-lam) ** (j - 1 - i) * forcing[i](t)
            return value - (level if j == 0 else 0.0)

        return derivative
    lam = sol.rate
    c = (sol.y_start - sol.particular(sol.t_start)) * (-lam) ** j
    qj = sol.particular.deriv(j) if j else sol.particular - level
    t_s = sol.t_start
    return lambda t: c * math.exp(-lam * (t - t_s)) + qj(t)


def _bracketed_roots(f, edges, skip_first: bool = False) -> list[tuple[float, int]]:
    """Roots of f, monotone on each ``[edges[i], edges[i+1]]``, with their directions."""
    out = []
    for i in range(len(edges) - 1):
        a, b = edges[i], edges[i + 1]
        if b <= a or (i == 0 and skip_first):
            continue
        fa, fb = f(a), f(b)
        if fa * fb < 0.0:
            r = optimize.brentq(f, a, b, xtol=_XTOL, rtol=4 * np.finfo(float).eps)
            out.append((r, 1 if fa < 0.0 else -1))
        elif fb == 0.0 and fa != 0.0 and not _touches(f, edges, i + 1, fa):
            out.append((b, 1 if fa < 0.0 else -1))
    return out


def _touches(f, edges, k, before) -> bool:
    """True when f, zero at ``edges[k]`` and of sign ``before`` just ahead of it, has that
    sign again after it: a touch, not a crossing. f is monotone between edges, so its
    sign after ``edges[k]`` is that at the next edge where it is not zero. At the last
    edge the level is reached at the end, which counts as a crossing."""
    for c in edges[k + 1:]:
        fc = f(c)
        if fc != 0.0:
            return (fc > 0.0) == (before > 0.0)
    return False


def _closed_form_crossings(sol, level, lo, hi, skip_start=False):
    # The (deg Q + 1)-th derivative is c (-lam)^K exp(...), which has no roots; each
    # lower derivative is monotone between the roots of the next one.
    order = len(sol.particular.coef)
    edges = [lo, hi]
    slow = sol.rate * (hi - lo) < 1.0
    for j in range(order - 1, 0, -1):
        roots = [r for r, _ in _bracketed_roots(_closed_form_derivative(sol, j, level, slow),
                                                edges)]
        edges = sorted({lo, hi, *roots})
    return _bracketed_roots(_closed_form_derivative(sol, 0, level), edges, skip_first=skip_start)


# -- numerical ------------------------------------------------------------------------


#: How far a bound extrapolated outside the range goes in one segment, as a factor [-]
#: on the larger size of its start and its one watched level (at least 1 m/s): the
#: engine's run needs a finite range, and this end of it is a wall, not an event. A
#: bound that reaches the wall carries on in a new segment with the same lines. (The
#: engine's exit test has a tolerance of 1e-12 of the range's largest speed, so a far
#: wall would blunt the watched level's.)
_WALL = 10.0


#: The default max_step caps a run at this share [-] of the engine's MAX_STEPS: a line
#: with a time constant tiny against the horizon is then limited by the error control
#: and stability (about 3.3 time constants a step) rather than refused.
_DEFAULT_STEPS_SHARE = 0.1


def _run_grid(t_s, t_end, t_out):
    """The output times of a run on ``[t_s, t_end]`` [s]: its ends and the sorted,
    distinct times of ``t_out`` strictly between them."""
    asked = np.unique(np.asarray(t_out, dtype=float))
    inner = asked[(asked > t_s) & (asked < t_end)]
    return np.concatenate([[t_s], inner, [t_end]])


@dataclass(frozen=True, eq=False)
class _LinePlant:
    """What :func:`fuzzyship.simulate.run_lines` needs of a plant, for one line: its
    one-rule table, the mass [kg], the absolute tolerance [m/s] and the first trial
    step [s]."""

    table: BlendTable
    total_mass: float
    atol: float
    first_step: float


@dataclass(frozen=True)
class _CloudPickled:
    """A callable as cloudpickle's bytes, inside an :class:`EngineSolution`'s state."""

    payload: bytes


@dataclass(frozen=True, eq=False)
class EngineSolution:
    """Dense output of a numerical linear solution: one engine run, evaluated anywhere.

    The run integrates ``m dy/dt = T(t) - a y - c`` from ``y(t_start) = y_start`` over
    ``[t_start, t_end]`` on a one-rule blend table of the line
    (:meth:`~fuzzyship.blend.BlendTable.line`), ending, with ``stop_at_exit``, where it
    first leaves ``speed_range``. It keeps the speeds the run wrote at its output
    times. At other times it runs the same integration again with them as outputs:
    the engine's steps do not depend on its output times (``docs/engine.md`` §7), so
    that evaluates the continuous extension of the same steps, to the bit. Ask for
    many times in one call: each call off the kept times is a whole run, and calls
    the thrust again (so it should be a function of time alone).

    Attributes
    ----------
    thrust : callable or None
        ``T(t)`` [N]; None in a solution unpickled without it (a lambda or a local
        function pickles only through cloudpickle, where it is installed), which then
        knows only its kept times.
    slope, intercept : float
        ``a`` [N s/m] and ``c`` [N].
    mass : float
        ``m`` [kg].
    t_start, y_start, t_end : float
        Start [s], initial speed [m/s] and end [s] of the run.
    speed_range : (float, float)
        The run's range [m/s].
    stop_at_exit : bool
        End the run where it first leaves the range (later speeds are NaN).
    rtol, atol, max_step : float
        The engine's tolerances [-, m/s] and longest step [s].
    stops : ndarray
        Times [s] at which steps end (declared jumps of the thrust).
    known_times, known_speeds : ndarray
        The run's output times [s] and speeds [m/s].
    """

    thrust: Callable
    slope: float
    intercept: float
    mass: float
    t_start: float
    y_start: float
    t_end: float
    speed_range: tuple[float, float]
    stop_at_exit: bool
    rtol: float
    atol: float
    max_step: float
    stops: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    known_times: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    known_speeds: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)

    def run(self, t_out) -> tuple[np.ndarray, np.ndarray, tuple[float, float] | None]:
        """The run with outputs at ``t_out`` [s]: its output times ``_run_grid(...)`` [s],
        its speeds there [m/s] and its first exit ``(time [s], speed [m/s])`` or None."""
        table = BlendTable.line(self.slope, self.intercept, self.speed_range)
        grid = _run_grid(self.t_start, self.t_end, t_out)
        thrust = self.thrust
        drive = replace(python_drive(lambda t, u: thrust(t), None, "thrust", name_of=thrust),
                        stops=self.stops)
        plant = _LinePlant(table, self.mass, self.atol, first_trial_step(self.mass, self.slope))
        out, _, res = run_lines(
            plant, drive, grid, np.array([self.y_start]), (NOMINAL,), rtol=self.rtol,
            mode=OUT_ALL, rows=parameter_rows(self.mass), hold=self.stop_at_exit,
            max_step=self.max_step, stop_at_exit=self.stop_at_exit)
        when = float(res[0, 0, RESULT_FIELDS.index("exit_time")])
        leave = None
        if self.stop_at_exit and math.isfinite(when):
            leave = (when, float(res[0, 0, RESULT_FIELDS.index("exit_speed")]))
        return grid, out[0, 0], leave

    def __getstate__(self) -> dict:
        """The state to pickle. A thrust that the standard pickle cannot take (a lambda,
        a local function) goes as cloudpickle's bytes where cloudpickle is installed
        (dask's dependency), which any pickler carries; without it, it is left out, and
        the unpickled solution has its kept times only (:meth:`__call__` says so)."""
        state = dict(self.__dict__)
        try:
            pickle.dumps(self.thrust)
        except (pickle.PicklingError, TypeError, AttributeError, RecursionError):
            state["thrust"] = None
            try:
                import cloudpickle
            except ImportError:
                return state
            try:
                state["thrust"] = _CloudPickled(cloudpickle.dumps(self.thrust))
            except (pickle.PicklingError, TypeError, AttributeError, RecursionError):
                pass
        return state

    def __setstate__(self, state: dict) -> None:
        thrust = state.get("thrust")
        if isinstance(thrust, _CloudPickled):
            try:
                import cloudpickle
            except ImportError:  # sent from a machine that had it, read on one without
                thrust = None
            else:
                thrust = cloudpickle.loads(thrust.payload)
        self.__dict__.update(state, thrust=thrust)

    def __call__(self, t) -> np.ndarray:
        """Speeds [m/s] at times ``t`` [s] in ``[t_start, t_end]``, shape of ``t``."""
        t = check_real("t", t)
        if t.size and not (self.t_start <= np.min(t) and np.max(t) <= self.t_end):
            raise DomainError(
                f"this run covers [{self.t_start!r}, {self.t_end!r}] s only, got t in "
                f"[{float(np.min(t))!r}, {float(np.max(t))!r}] s"
            )
        grid, speeds = self.known_times, self.known_speeds
        at = np.clip(np.searchsorted(grid, t), 0, max(grid.size - 1, 0))
        if not (grid.size and np.array_equal(grid[at], t)):
            if self.thrust is None:
                raise ParameterError(
                    "this numerical solution was unpickled without its thrust (a lambda "
                    "or a local function pickles only through cloudpickle, which was not "
                    "installed where it was pickled or here), so it knows its speeds only at "
                    f"its {grid.size} kept times (known_times); ask for those, or give the "
                    "thrust as a module-level function to keep it evaluable anywhere"
                )
            grid, speeds, _ = self.run(t)
            at = np.searchsorted(grid, t)
        return speeds[at]


def _numerical(thrust, a, c, m, t_s, y_s, t_end, events, rtol, atol, max_step, stops,
               t_out=()):
    """The engine on [t_s, t_end]; returns (LinearSolution, (t_hit, event index) or None).

    ``events`` are ``(level, direction)`` pairs: the levels bounding the sub-interval
    (-1 below, +1 above), or one of them for a bound outside the range. The run's range
    is the sub-interval; a single level's range is closed on the far side by a wall
    ``_WALL`` times the larger size of the level and the start beyond the start, and
    reaching the wall gives the hit ``(time, None)``. ``max_step`` None is the line's
    time constant ``m / a`` [s], or longer where capping at it would take more than
    ``_DEFAULT_STEPS_SHARE`` of the steps the engine allows over the span; ``stops``
    are times [s] at which steps end. The solution keeps its speeds at the times
    ``t_out`` [s] in its span.
    """
    if t_end <= t_s:
        return LinearSolution(a, c, m, t_s, y_s, None, None, t_s), None
    below = [level for level, direction in events if direction < 0]
    above = [level for level, direction in events if direction > 0]
    if not events:  # no event: any range, the line carries on past it
        width = max(1.0, abs(y_s))
        lo, hi = y_s - width, y_s + width
    else:
        # the wall is beyond the start too: a bound on it carries on from there
        wall = _WALL * max(1.0, abs(y_s), *(abs(level) for level, _ in events))
        lo = below[0] if below else min(y_s, above[0]) - wall
        hi = above[0] if above else max(y_s, below[0]) + wall
    if max_step is None:  # the time constant, unless the horizon would need too many
        max_step = max(m / a, (t_end - t_s) / (_DEFAULT_STEPS_SHARE * MAX_STEPS))
    spec = EngineSolution(thrust, a, c, m, t_s, y_s, t_end, (lo, hi), bool(events), rtol,
                          atol, max_step, stops)
    grid, speeds, leave = spec.run(t_out)
    hit = None
    if leave is not None:
        direction = 1 if leave[1] >= hi else -1
        index = [i for i, (_, d) in enumerate(events) if d == direction]
        # the wall: (time, None), the bound carries on from there
        hit = (leave[0], index[0] if index else None)
    t_stop = hit[0] if hit else t_end
    dense = replace(spec, known_times=_readonly(grid), known_speeds=_readonly(speeds))
    return LinearSolution(a, c, m, t_s, y_s, None, dense, t_stop), hit


@_renamed_arguments(forcing="thrust", y0="u0")
def linear_solution(
    thrust,
    slope: float,
    intercept: float,
    t0: float,
    u0: float,
    *,
    mass: float = 1.0,
    t_end: float | None = None,
    method: str = "auto",
    rtol: float = 1e-11,
    atol: float = 1e-12,
    max_step: float | None = None,
    time_breakpoints=None,
) -> LinearSolution:
    """Solve ``m dy/dt = T(t) - slope*y - intercept``, ``y(t0) = u0``, eqs. (1.10)-(1.15).

    Parameters
    ----------
    thrust : Polynomial, numpy.poly1d, float or callable
        Net surge force T(t) [N]; see :func:`as_thrust`. (``forcing=`` is a deprecated
        alias.)
    slope : float
        ``a`` [N s/m], > 0.
    intercept : float
        ``c`` [N].
    t0 : float
        Initial time [s].
    u0 : float
        Initial speed ``y(t0)`` [m/s]. (``y0=`` is a deprecated alias.)
    mass : float, default 1
        ``m`` [kg].
    t_end : float, optional
        End of the time span [s]; required by the numerical method.
    method : {"auto", "closed", "numerical"}
        ``"auto"`` uses the closed form for a polynomial thrust, the engine otherwise.
    rtol, atol : float
        Tolerances of the engine's Dormand-Prince 5(4) [-, m/s].
    max_step : float, optional
        Largest integration step [s] (numerical method only); its default (the time
        constant ``mass / slope``) and what it guarantees are those of
        :func:`bounding_solutions`.
    time_breakpoints : array_like, optional
        Times [s] at which the thrust may jump, as in :func:`bounding_solutions`.

    Returns
    -------
    LinearSolution
    """
    a, c, m = _check_line(slope, intercept, mass)
    t0 = float(check_finite("t0", t0))
    u0 = float(check_finite("u0", u0))
    f, closed = _thrust_and_method(thrust, method)
    if closed:
        return LinearSolution.closed_form(f, a, c, m, t0, u0)
    if t_end is None:
        raise ParameterError("the numerical method needs t_end, the end of the time span [s]")
    t_end = float(check_finite("t_end", t_end))
    if t_end < t0:
        raise ParameterError(f"t_end must be >= t0 = {t0!r}, got {t_end!r}")
    rtol, atol, max_step = _check_tolerances(rtol, atol, max_step)
    stops = _check_time_breakpoints(time_breakpoints, t0, t_end)
    _check_time_law(f, t0, t_end, u0, (u0 - 1.0, u0 + 1.0))
    return _numerical(f, a, c, m, t0, u0, t_end, [], rtol, atol, max_step, stops)[0]


#: The rounding of a polynomial's evaluation [-], per unit of its terms' sum and degree
#: (Horner's scheme: about 2 n eps for degree n), and the share [-, of the speeds'
#: scale] of speed error it may cause before a closed form stops calling itself rigorous.
_HORNER_ROUNDING = 2.0 * np.finfo(float).eps
_THRUST_ROUNDING_SHARE = 1e-9


def _thrust_rounding(thrust: Polynomial, t0: float, t_end: float) -> tuple[float, float]:
    """``(terms, rounding)`` [N] of evaluating ``thrust`` on ``[t0, t_end]``: the largest
    ``sum_k |c_k| |x|^k`` in the polynomial's own (mapped) variable ``x``, at an end of
    the span, and Horner's bound ``2 n eps`` times it on the rounding."""
    off, scl = thrust.mapparms()
    coef = np.abs(np.atleast_1d(thrust.coef))
    terms = max(float(Polynomial(coef)(abs(off + scl * t))) for t in (t0, t_end))
    return terms, _HORNER_ROUNDING * max(1, coef.size) * terms


def _thrust_and_method(thrust, method):
    if method not in METHODS:
        raise ParameterError(f"method must be {join(METHODS)}, got {method!r}")
    f = as_thrust(thrust)
    is_poly = isinstance(f, Polynomial)
    if method == "closed" and not is_poly:
        raise ParameterError(
            "method='closed' needs a polynomial thrust (numpy.polynomial.Polynomial or a "
            f"number), got the callable {thrust!r}"
        )
    if method == "numerical" and is_poly:
        return (lambda t, p=f: float(p(t))), False
    return f, is_poly


def _check_time_law(thrust, t0: float, t_end: float, u0: float, speed_range) -> None:
    """Refuse a callable ``T(t)`` whose force at one time changes with the calls made in
    between (a call counter, random draws), as :func:`~fuzzyship.simulate.simulate`
    does: the engine calls it at every stage, and retries rejected steps, so such a
    thrust would give a plausible, wrong solution."""
    drive = python_drive(lambda t, u: thrust(t), None, "thrust callable", name_of=thrust)
    check_stateless(drive, t0, t_end, np.array([u0]), speed_range, of_time=True)


def _check_tolerances(rtol, atol, max_step):
    rtol = check_positive("rtol", rtol)
    atol = check_positive("atol", atol)
    if max_step is not None:
        max_step = check_positive("max_step", max_step)
    return rtol, atol, max_step


def _check_time_breakpoints(time_breakpoints, t0, t_end) -> np.ndarray:
    """Declared jump times [s] strictly inside ``(t0, t_end)``, sorted and distinct."""
    if time_breakpoints is None:
        return np.zeros(0)
    arr = check_finite("time_breakpoints", time_breakpoints)
    if arr.ndim > 1:
        raise ParameterError(
            f"time_breakpoints must be a 1-D array of times [s], got shape {arr.shape}")
    arr = np.unique(np.atleast_1d(arr))
    return arr[(arr > t0) & (arr < t_end)]


# -- tracking through sub-intervals ---------------------------------------------------


@dataclass(frozen=True)
class Segment:
    """A time span on which one bound follows one pair of lines (or slides on a breakpoint).

    Attributes
    ----------
    bound : {"lower", "upper"}
        Which bounding solution.
    index : int
        Sub-interval whose lines are used, ``[breakpoints[index], breakpoints[index+1]]``.
    kind : {"inside", "outside", "sliding"}
        ``"inside"``: the bound is in its sub-interval; ``"outside"``: it left the
        whole range and is extrapolated with the edge lines (``extrapolate=True``
        only); ``"sliding"``: it is held on a breakpoint whose two neighbouring lines
        push it back from both sides (a Filippov sliding mode).
    t_start, t_stop : float
        The span [s].
    visit_start : float
        When the bound entered this sub-interval in its current visit [s].
    solution : LinearSolution or None
        The linear solution followed (None while sliding).
    hold_speed : float
        Speed [m/s] held while sliding (NaN otherwise).
    """

    bound: str
    index: int
    kind: str
    t_start: float
    t_stop: float
    visit_start: float
    solution: LinearSolution | None
    hold_speed: float = math.nan

    @property
    def constant(self) -> float | None:
        """The paper's d or D of this segment [m/s] (closed form only)."""
        return None if self.solution is None else self.solution.constant

    def __call__(self, t):
        """Speed [m/s] at times ``t`` [s] (closed forms extend beyond the span)."""
        if self.solution is None:
            return np.full(np.shape(t), self.hold_speed)
        return self.solution(t)


@dataclass(frozen=True)
class _State:
    kind: str  # "inside", "outside", "sliding", "stopped"
    index: int
    t: float
    y: float
    visit_start: float


def _line(lin: Linearization, bound: str) -> tuple[float, float]:
    # the lower speed follows the upper resistance line and vice versa (eqs. 1.10-1.11)
    return lin.slope, lin.upper_intercept if bound == "lower" else lin.lower_intercept


def _velocity(thrust, lin, bound, t, y, mass) -> float:
    a, c = _line(lin, bound)
    return (_force(thrust, t) - a * y - c) / mass


def _state_at_breakpoint(thrust, lins, bound, j, t, mass, visit_start, came_from):
    """Where a bound at breakpoint ``j`` goes next: sub-interval j (above), j-1 or sliding."""
    p = lins[j].u_a
    v_up = _velocity(thrust, lins[j], bound, t, p, mass)  # with the lines above
    v_dn = _velocity(thrust, lins[j - 1], bound, t, p, mass)  # with the lines below
    if v_up > 0.0 and v_dn < 0.0:  # repelling: take the tighter side
        k = j if bound == "lower" else j - 1
    elif v_up > 0.0:
        k = j
    elif v_dn < 0.0:
        k = j - 1
    else:  # both push towards p
        k = came_from if came_from in (j - 1, j) else j
        return _State("sliding", k, t, p, visit_start if k == came_from else t)
    return _State("inside", k, t, p, visit_start if k == came_from else t)


def _initial_state(thrust, lins, p, bound, t0, y0, mass):
    n = len(lins)
    j = int(np.searchsorted(p, y0))
    if j < len(p) and p[j] == y0:  # on a breakpoint
        if j == 0:
            k = 0
            ok = _velocity(thrust, lins[0], bound, t0, y0, mass) >= 0.0
            return _State("inside" if ok else "exit-down", k, t0, y0, t0)
        if j == n:
            ok = _velocity(thrust, lins[-1], bound, t0, y0, mass) <= 0.0
            return _State("inside" if ok else "exit-up", n - 1, t0, y0, t0)
        return _state_at_breakpoint(thrust, lins, bound, j, t0, mass, t0, None)
    return _State("inside", j - 1, t0, y0, t0)


def _nudge(h, r, t_end):
    """Smallest ``r' >= r`` (within ~1e-9 s) with ``h(r') > 0``, or None.

    Used at the end of a sliding mode: the new segment must start where its lines
    strictly push the bound off the breakpoint, or it would slide straight back.
    """
    step = 4 * np.finfo(float).eps * max(1.0, abs(r))
    x = r
    for _ in range(24):
        if h(x) > 0.0:
            return x
        if x >= t_end:
            return None
        x = min(r + step, t_end)
        step *= 2.0
    return None


def _first_positive(h, t_s, t_end, thrust, level_poly, scan):
    """First time in (t_s, t_end] with ``h(t) > 0``, h = +-(T - line value)."""
    if isinstance(thrust, Polynomial):
        roots = level_poly.roots()
        roots = np.sort(roots.real[(np.abs(roots.imag) <= 1e-9 * (1 + np.abs(roots.real)))])
        for r in [t_s, *roots[(roots > t_s) & (roots <= t_end)]]:
            x = _nudge(h, float(r), t_end)
            if x is not None:
                return x
        return None
    grid = np.linspace(t_s, t_end, scan + 1)
    prev = t_s
    for x in grid[1:]:
        if h(x) > 0.0:
            lo, hi = prev, x
            while hi - lo > _XTOL * max(1.0, abs(hi)) * 10:
                mid = 0.5 * (lo + hi)
                if mid in (lo, hi):
                    break
                lo, hi = (lo, mid) if h(mid) > 0.0 else (mid, hi)
            return hi
        prev = x
    return None


def _slide(thrust, lins, bound, state, t_end, scan):
    """End of a sliding mode on breakpoint p: (time, new sub-interval) or None."""
    j = state.index if lins[state.index].u_a == state.y else state.index + 1
    p = lins[j].u_a
    a_up, c_up = _line(lins[j], bound)
    a_dn, c_dn = _line(lins[j - 1], bound)
    high, low = a_up * p + c_up, a_dn * p + c_dn  # slide while low <= T <= high
    f = thrust

    def h_up(t):
        return _force(f, t) - high

    def h_dn(t):
        return low - _force(f, t)

    poly = isinstance(f, Polynomial)
    t_up = _first_positive(h_up, state.t, t_end, f, f - high if poly else None, scan)
    t_dn = _first_positive(h_dn, state.t, t_end, f, f - low if poly else None, scan)
    candidates = [(t, k) for t, k in ((t_up, j), (t_dn, j - 1)) if t is not None]
    return min(candidates) if candidates else None


def _track_one(bound, lins, p, thrust, closed, t0, y0, t_end, mass, extrapolate, opts):
    """Segments and exits ``(time [s], speed [m/s])`` of one bound on [t0, t_end]."""
    n = len(lins)
    segments: list[Segment] = []
    exits: list[tuple[float, float]] = []
    state = _initial_state(thrust, lins, p, bound, t0, y0, mass)
    if state.kind.startswith("exit"):
        exits.append((t0, y0))
        if not extrapolate:
            return segments, exits
        state = _State("outside", state.index, t0, y0, t0)
    while len(segments) < MAX_SEGMENTS:
        if state.kind == "sliding":
            end = _slide(thrust, lins, bound, state, t_end, opts["scan"])
            t_stop = end[0] if end else t_end
            segments.append(Segment(bound, state.index, "sliding", state.t, t_stop,
                                    state.visit_start, None, state.y))
            if end is None:
                return segments, exits
            k = end[1]
            visit = state.visit_start if k == state.index else end[0]
            state = _State("inside", k, end[0], state.y, visit)
            continue

        k = state.index
        a, c = _line(lins[k], bound)
        if state.kind == "inside":
            events = [(p[k], -1), (p[k + 1], 1)]
        elif state.y <= p[0]:  # outside below the range: watch for re-entry
            events = [(p[0], 1)]
        else:
            events = [(p[-1], -1)]
        if closed:
            sol = LinearSolution.closed_form(thrust, a, c, mass, state.t, state.y)
            hit = None
            for i, (level, direction) in enumerate(events):
                at = abs(state.y - level) <= 1e-12 * max(1.0, abs(level))
                for r, d in _closed_form_crossings(sol, level, state.t, t_end, skip_start=at):
                    if d == direction and r > state.t:
                        hit = min(hit, (r, i)) if hit else (r, i)
                        break
        else:
            sol, hit = _numerical(thrust, a, c, mass, state.t, state.y, t_end, events,
                                  opts["rtol"], opts["atol"], opts["max_step"], opts["stops"],
                                  opts["t"])
        t_stop = hit[0] if hit else t_end
        segments.append(Segment(bound, k, state.kind, state.t, t_stop, state.visit_start, sol))
        if hit is None:
            return segments, exits
        t_hit = hit[0]
        if hit[1] is None:  # an extrapolated bound at the numerical run's wall: on
            # below the range it watches for rising through p[0]: the wall is below
            wall = sol.ode.speed_range[0 if events[0][1] > 0 else 1]
            state = _State("outside", k, t_hit, wall, state.visit_start)
            continue
        level, direction = events[hit[1]]
        if state.kind == "outside":  # back into the range, same edge sub-interval
            state = _State("inside", k, t_hit, level, state.visit_start)
        elif (direction < 0 and k == 0) or (direction > 0 and k == n - 1):
            exits.append((t_hit, level))
            if not extrapolate:
                return segments, exits
            state = _State("outside", k, t_hit, level, state.visit_start)
        else:
            j = k if direction < 0 else k + 1
            state = _state_at_breakpoint(thrust, lins, bound, j, t_hit, mass,
                                         state.visit_start, k)
    raise FuzzyshipError(
        f"the {bound} bound needed more than {MAX_SEGMENTS} segments before t={t_end!r} s; "
        "it chatters between sub-intervals"
    )


def _evaluate(segments, t):
    """Values [m/s] and segment numbers (-1 where no segment covers t)."""
    y = np.full(t.shape, np.nan)
    which = np.full(t.shape, -1)
    for i, seg in enumerate(segments):
        mask = (t >= seg.t_start) & (t <= seg.t_stop)
        if np.any(mask):
            y[mask] = seg(t[mask])
            which[mask] = i
    return y, which


# -- results --------------------------------------------------------------------------


def _readonly(x):
    x = np.asarray(x, dtype=float)
    x.flags.writeable = False
    return x


@dataclass(frozen=True, eq=False)
class BoundsResult:
    """Lower and upper bounding speeds over time, with the paper's band and estimate.

    Built by :func:`bounding_solutions`, :func:`subinterval_bounds` and
    :func:`track_bounds`. All arrays are read-only and have the shape of ``t``; they
    hold NaN where a bound has left the range (unless ``extrapolate=True``).

    Attributes
    ----------
    t : ndarray
        Times [s].
    lower, upper : ndarray
        Bounding speeds y (eq. 1.10) and Y (eq. 1.11) [m/s].
    band : ndarray
        ``2Δ`` of eq. (1.17) [m/s]: ``(b - B)/a (1 - exp(-a (t - t0)/m))`` with the lines
        of the sub-interval the lower bound is in and ``t0`` the earliest time either
        bound entered it in the current visit (the paper's Tables 2.1-2.4).
    estimate : ndarray
        ``y + Δ`` [m/s], the paper's ``y_śr``.
    beta_percent : ndarray
        ``Δ / (y + Δ) * 100`` [%], the paper's β.
    difference : ndarray
        ``Y - y`` [m/s], the actual gap. It equals ``band`` for a single interval from a
        common t0; after switching the two bounds no longer share a t0 and it differs.

    breakpoints : ndarray
        The partition [m/s]; sub-interval k is ``[breakpoints[k], breakpoints[k+1]]``.
    linearizations : tuple of Linearization
        Lines of each sub-interval.
    lower_segments, upper_segments : tuple of Segment
        How each bound was followed.
    exits : tuple of DomainExit
        Every time a bound left the whole range, lower bound first, each in time order;
        empty when both stayed inside (as ``exits`` of
        :class:`fuzzyship.simulate.SimulationResult`). A bound continued with
        ``extrapolate=True`` may leave more than once.
    mass : float
        [kg].
    rigour : str
        Why the bounds are not a theorem about the lines, or empty when they are (as
        :attr:`fuzzyship.simulate.SimulationResult.rigour`): the closed forms of a
        polynomial thrust are exact, unless floating point cannot evaluate the
        polynomial at its times (power-basis terms that cancel, far from ``t = 0``;
        ``docs/closed_form.md``); a callable thrust is seen only
        at the integration's stages, so a feature of it shorter than the steps (a pulse
        between samples) can be missed unless its times are in ``time_breakpoints``
        and ``max_step`` is shorter than it.

    Notes
    -----
    ``lower_exits`` and ``upper_exits`` (the exit times [s] of each bound) are
    deprecated: use ``[e.time for e in result.exits if e.trajectory == "lower"]``.

    Only ``lower`` and ``upper`` are guaranteed: the true speed lies between them, and
    its distance to either is at most ``difference``. Eq. (1.17) assumes that both
    bounds start from one speed at ``t0``; after a switch of sub-interval they do not, so
    ``band``, ``estimate`` and ``beta_percent`` are then the paper's printed columns, not
    error bounds. On the paper's problem (Tables 2.3 and 2.4) the true speed lies
    outside ``estimate ± band/2`` from the first switch on: at t = 0.30 s β is 0.12 %
    and the true speed is 3.7 % from the estimate (docs/paper.md, "The band after a
    switch").
    """

    t: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    band: np.ndarray
    estimate: np.ndarray
    beta_percent: np.ndarray
    difference: np.ndarray
    breakpoints: np.ndarray
    linearizations: tuple[Linearization, ...]
    lower_segments: tuple[Segment, ...]
    upper_segments: tuple[Segment, ...]
    exits: tuple[DomainExit, ...]
    mass: float
    rigour: str = "not assessed"

    @property
    def rigorous(self) -> bool:
        """True when :attr:`rigour` is empty: the closed forms of a polynomial thrust."""
        return not self.rigour

    @staticmethod
    def _switches(segments) -> tuple[float, ...]:
        pairs = zip(segments[:-1], segments[1:], strict=True)
        return tuple(s.t_start for prev, s in pairs if s.index != prev.index)

    @property
    def lower_switch_times(self) -> tuple[float, ...]:
        """Times [s] at which the lower bound moved to a neighbouring sub-interval."""
        return self._switches(self.lower_segments)

    @property
    def upper_switch_times(self) -> tuple[float, ...]:
        """Times [s] at which the upper bound moved to a neighbouring sub-interval."""
        return self._switches(self.upper_segments)

    @property
    def lower_constants(self) -> tuple[float | None, ...]:
        """The paper's d of each lower segment [m/s] (d, d1, d2, d3 of eqs. 2.7-2.27)."""
        return tuple(s.constant for s in self.lower_segments)

    @property
    def upper_constants(self) -> tuple[float | None, ...]:
        """The paper's D of each upper segment [m/s] (D, D1, D2, D3)."""
        return tuple(s.constant for s in self.upper_segments)

    def _exit_times(self, trajectory: str) -> tuple[float, ...]:
        return tuple(e.time for e in self.exits if e.trajectory == trajectory)

    @property
    def lower_exits(self) -> tuple[float, ...]:
        """Deprecated: the times [s] at which the lower bound left the range.

        Use ``[e.time for e in result.exits if e.trajectory == "lower"]``.
        """
        _deprecated(
            "BoundsResult.lower_exits is deprecated and will be removed in the next release; "
            "use BoundsResult.exits (DomainExit records, as fuzzyship.simulate returns): "
            "[e.time for e in result.exits if e.trajectory == 'lower']"
        )
        return self._exit_times("lower")

    @property
    def upper_exits(self) -> tuple[float, ...]:
        """Deprecated: the times [s] at which the upper bound left the range.

        Use ``[e.time for e in result.exits if e.trajectory == "upper"]``.
        """
        _deprecated(
            "BoundsResult.upper_exits is deprecated and will be removed in the next release; "
            "use BoundsResult.exits (DomainExit records, as fuzzyship.simulate returns): "
            "[e.time for e in result.exits if e.trajectory == 'upper']"
        )
        return self._exit_times("upper")

    @property
    def left_range(self) -> bool:
        """True if either bound left the partitioned range (``exits`` is not empty)."""
        return bool(self.exits)

    @property
    def valid(self) -> np.ndarray:
        """True before either bound first left the range: there the enclosure is guaranteed.

        (A bound extrapolated past an exit is no longer guaranteed, even after it
        re-enters the range.)
        """
        ok = np.isfinite(self.lower) & np.isfinite(self.upper)
        if self.exits:
            ok &= self.t < min(e.time for e in self.exits)
        return ok

    def plot(self, ax=None, **kwargs):
        """Plot the bounds; see :func:`fuzzyship.plot.plot_bounds`.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; the current pyplot Axes if None.
        **kwargs
            Passed to :func:`fuzzyship.plot.plot_bounds`.
        """
        from .plot import plot_bounds

        return plot_bounds(self, ax=ax, **kwargs)


def _band(lins, lo_segs, lo_which, up_segs, up_which, t, mass):
    band = np.full(t.shape, np.nan)
    for i in np.flatnonzero(lo_which >= 0):
        seg = lo_segs[lo_which[i]]
        t0 = seg.visit_start
        if up_which[i] >= 0 and up_segs[up_which[i]].index == seg.index:
            t0 = min(t0, up_segs[up_which[i]].visit_start)
        lin = lins[seg.index]
        band[i] = lin.force_band / lin.slope * -math.expm1(-lin.slope * (t[i] - t0) / mass)
    return band


def _check_times(t, t0):
    t = check_finite("t", t)
    if t.ndim > 1:
        raise ParameterError(f"t must be a scalar or 1-D array of times [s], got shape {t.shape}")
    t = np.atleast_1d(t)
    if t.size == 0:
        raise ParameterError("t must hold at least one time [s]")
    if np.any(t < t0):
        raise ParameterError(f"t must be >= t0 = {t0!r} s, got min(t) = {float(np.min(t))!r}")
    return t


def _check_u0(u0) -> float:
    """One initial speed [m/s] as a float (this module solves a single scenario)."""
    arr = check_finite("u0", u0)
    if arr.ndim != 0:
        raise ParameterError(
            f"u0 must be one initial speed [m/s], got an array of shape {arr.shape}: "
            "fuzzyship.bounds solves one scenario per call (simulate takes an array of u0)"
        )
    return float(arr)


@_renamed_arguments(forcing="thrust", initial_speed="u0")
def track_bounds(
    linearizations: Sequence[Linearization],
    thrust,
    t,
    u0: float,
    *,
    t0: float = 0.0,
    mass: float = 1.0,
    method: str = "auto",
    extrapolate: bool = False,
    rtol: float = 1e-11,
    atol: float = 1e-12,
    max_step: float | None = None,
    time_breakpoints=None,
    scan: int = 2000,
) -> BoundsResult:
    """Bounding solutions through contiguous sub-intervals with given lines.

    The workhorse behind :func:`bounding_solutions` and :func:`subinterval_bounds`.

    Parameters
    ----------
    linearizations : sequence of Linearization
        Lines of each sub-interval, contiguous (``lins[k].u_b == lins[k+1].u_a``).
    thrust, t, u0, t0, mass, method, extrapolate, rtol, atol, max_step, time_breakpoints
        As in :func:`subinterval_bounds`. (``forcing=`` and ``initial_speed=`` are
        deprecated aliases of ``thrust=`` and ``u0=``.)
    scan : int, default 2000
        Grid points used to locate the end of a sliding mode for a callable thrust.

    Returns
    -------
    BoundsResult
    """
    lins = tuple(linearizations)
    if not lins or not all(isinstance(lin, Linearization) for lin in lins):
        raise ParameterError(
            f"linearizations must be a non-empty sequence of Linearization, got {linearizations!r}"
        )
    for k, lin in enumerate(lins):
        # Linearization does not validate itself; a hand-built one must still make sense
        if not (lin.slope > 0.0 and lin.upper_intercept >= lin.lower_intercept
                and lin.u_a < lin.u_b):
            raise ParameterError(
                f"linearization {k} must have slope > 0, upper_intercept >= lower_intercept "
                f"and u_a < u_b, got {lin!r}"
            )
    for k in range(len(lins) - 1):
        if lins[k].u_b != lins[k + 1].u_a:
            raise ParameterError(
                f"linearizations must be contiguous, but sub-interval {k} ends at "
                f"{lins[k].u_b!r} m/s and sub-interval {k + 1} starts at {lins[k + 1].u_a!r} m/s"
            )
    p = np.array([lins[0].u_a] + [lin.u_b for lin in lins])
    t0 = float(check_finite("t0", t0))
    t = _check_times(t, t0)
    y0 = _check_u0(u0)
    if not p[0] <= y0 <= p[-1]:
        raise ParameterError(
            f"u0 = {u0!r} m/s is outside the range "
            f"[{float(p[0])!r}, {float(p[-1])!r}] m/s of the linearization"
        )
    mass = check_positive("mass", mass)
    if not isinstance(extrapolate, bool):
        raise ParameterError(f"extrapolate must be True or False, got {extrapolate!r}")
    if isinstance(scan, bool) or not isinstance(scan, (int, np.integer)) or scan < 2:
        raise ParameterError(f"scan must be an integer >= 2, got {scan!r}")
    rtol, atol, max_step = _check_tolerances(rtol, atol, max_step)
    thrust, closed = _thrust_and_method(thrust, method)
    t_end = float(np.max(t))
    opts = {"rtol": rtol, "atol": atol, "max_step": max_step, "scan": int(scan), "t": t,
            "stops": _check_time_breakpoints(time_breakpoints, t0, t_end)}
    if not closed:
        _check_time_law(thrust, t0, t_end, y0, (float(p[0]), float(p[-1])))

    tracked = {}
    records: list[DomainExit] = []
    for bound in BOUNDS:
        segs, exits = _track_one(bound, lins, p, thrust, closed, t0, y0, t_end, mass,
                                 extrapolate, opts)
        tracked[bound] = tuple(segs)
        for te, speed in exits:
            records.append(DomainExit(0, bound, float(te), float(speed)))
            what = ("values after it continue with the edge lines and are not guaranteed"
                    if extrapolate else "values after it are NaN")
            warnings.warn(
                f"the {bound} bound left the range [{float(p[0])!r}, {float(p[-1])!r}] m/s "
                f"at t={te:.6g} s; "
                f"{what} (see result.exits)",
                DomainWarning,
                stacklevel=_stacklevel(),
            )
    lo_segs, up_segs = tracked["lower"], tracked["upper"]
    lower, lo_which = _evaluate(lo_segs, t)
    upper, up_which = _evaluate(up_segs, t)
    band = _band(lins, lo_segs, lo_which, up_segs, up_which, t, mass)
    estimate = lower + band / 2
    with np.errstate(divide="ignore", invalid="ignore"):
        beta = band / 2 / estimate * 100.0
    bp = p.copy()
    bp.flags.writeable = False
    rigour = ""
    if closed:
        # the closed forms are exact, but only for the thrust as floating point can
        # evaluate it: a power basis whose terms cancel at these times loses digits
        terms, rounding = _thrust_rounding(thrust, t0, t_end)
        speed_error = rounding * min(1.0 / min(lin.slope for lin in lins),
                                     max(t_end - t0, 0.0) / mass)
        scale = max(1.0, float(np.max(np.abs(p))))
        if speed_error > _THRUST_ROUNDING_SHARE * scale:
            rigour = (f"thrust polynomial: its terms reach {terms:.3g} N "
                      f"at these times, so floating point evaluates it only to about "
                      f"{rounding:.2g} N, which can move the speeds by up to about "
                      f"{speed_error:.2g} m/s; "
                      + ("measure time from the start (t0 = 0), so that it is written in "
                         "powers of the time since the start" if t0 != 0.0 else
                         "split the run into shorter spans, each with time measured from "
                         "its own start"))
    else:
        rigour = ("numerical method: the linear solutions are numerical (the engine's error "
                  f"control at rtol {rtol:g}, with no margin), and the thrust is seen only at "
                  "the integration's stages (and on a grid of scan points while a bound "
                  "slides), so a feature of it shorter than a step can be missed")
        if opts["stops"].size and max_step is not None:
            rigour += (f" (time_breakpoints and max_step = {max_step!r} s declared: no step "
                       "crosses a declared jump or is longer than max_step)")
        else:
            rigour += ("; declare its jump times in time_breakpoints and a max_step shorter "
                       "than its shortest feature")
    return BoundsResult(
        _readonly(t), _readonly(lower), _readonly(upper), _readonly(band), _readonly(estimate),
        _readonly(beta), _readonly(upper - lower), bp, lins, lo_segs, up_segs, tuple(records),
        mass, rigour,
    )


@_renamed_arguments(forcing="thrust", initial_speed="u0")
def bounding_solutions(
    linearization: Linearization,
    thrust,
    t,
    u0: float,
    *,
    t0: float = 0.0,
    mass: float = 1.0,
    method: str = "auto",
    extrapolate: bool = False,
    rtol: float = 1e-11,
    atol: float = 1e-12,
    max_step: float | None = None,
    time_breakpoints=None,
) -> BoundsResult:
    """Lower and upper speeds from one secant/tangent pair, eqs. (1.10)-(1.17).

    Parameters
    ----------
    linearization : Linearization
        Lines on ``[u_a, u_b]`` from :func:`fuzzyship.linearize.linearize`. The lower
        speed uses ``upper_intercept`` (the secant for convex R), the upper speed
        ``lower_intercept`` (the tangent).
    thrust : Polynomial, numpy.poly1d, float or callable
        Net surge force T(t) [N], as in :func:`fuzzyship.simulate.simulate`: a
        :class:`numpy.polynomial.Polynomial` (closed form; ``Polynomial([1, 0, 1])`` is
        ``1 + t**2``), a number or a callable ``T(t)``; see :func:`as_thrust`. A bare
        array is refused (:class:`~fuzzyship.errors.ParameterError`): simulate reads it
        as samples, so here it would be ambiguous. (``forcing=`` is a deprecated alias.)
    t : array_like
        Output times [s], each >= ``t0``.
    u0 : float
        Initial speed ``y(t0) = Y(t0)`` [m/s], inside ``[u_a, u_b]``, as ``u0`` of
        :func:`fuzzyship.simulate.simulate` (one scenario). (``initial_speed=`` is a
        deprecated alias.)
    t0 : float, default 0
        Initial time [s].
    mass : float, default 1
        ``m`` [kg] of ``m dy/dt = T - a y - b``.
    method : {"auto", "closed", "numerical"}
        Closed form for a polynomial thrust, the engine otherwise (``"auto"``).
    extrapolate : bool, default False
        What happens after a bound leaves ``[u_a, u_b]`` (always reported with a
        :class:`~fuzzyship.errors.DomainWarning` and in ``exits``): False gives NaN,
        True continues with the same lines, as the paper's Table 2.1 does for Y at
        t = 4 s.
    rtol : float, default 1e-11
        Relative tolerance [-] of the engine (numerical method only).
    atol : float, default 1e-12
        Absolute tolerance [m/s] of the engine (numerical method only).
    max_step : float, optional
        Largest integration step [s] (numerical method only). Default: the time
        constant ``mass / slope`` of the line followed, so that a bound at rest still
        samples the thrust that often (a safety net, not a contract: a ship's time
        constant is minutes; and over more than 20,000 time constants it gives way to
        the error control). With ``time_breakpoints`` it is the contract for a
        callable thrust, as in :func:`fuzzyship.simulate.simulate`: a feature of the
        thrust between breakpoints lasting longer than about ``max_step`` is seen; a
        shorter pulse may fall between samples. ``result.rigour`` says which applies.
    time_breakpoints : array_like, optional
        Times [s] at which the thrust may jump or kink (``simulate``'s
        ``breakpoints``; here ``breakpoints`` are speeds): no integration step crosses
        one, and the thrust is evaluated one-sided on each side of it (numerical method
        only).

    Returns
    -------
    BoundsResult
        With ``band`` exactly eq. (1.17), ``estimate = y + Δ`` and β; the constants
        d and D of eqs. (1.14)-(1.15) are ``lower_constants[0]`` and
        ``upper_constants[0]``.

    Examples
    --------
    The worked example (2.1)-(2.8): d = 2.984, D = 2.534.

    >>> from numpy.polynomial import Polynomial
    >>> from fuzzyship import PowerLaw, linearize
    >>> thrust = Polynomial([1, 0, 1])  # T = 1 + t**2 [N]
    >>> res = bounding_solutions(linearize(PowerLaw(1, 2), 1, 4), thrust, [0.5], u0=4.0)
    >>> round(res.lower_constants[0], 6), round(res.upper_constants[0], 6)
    (2.984, 2.534)
    """
    if not isinstance(linearization, Linearization):
        raise ParameterError(
            f"linearization must be a Linearization (see fuzzyship.linearize), "
            f"got {linearization!r}"
        )
    return track_bounds(
        [linearization], thrust, t, u0, t0=t0, mass=mass, method=method,
        extrapolate=extrapolate, rtol=rtol, atol=atol, max_step=max_step,
        time_breakpoints=time_breakpoints,
    )


@_renamed_arguments(forcing="thrust", initial_speed="u0")
def subinterval_bounds(
    curve,
    breakpoints,
    thrust,
    t,
    u0: float,
    *,
    t0: float = 0.0,
    mass: float = 1.0,
    method: str = "auto",
    extrapolate: bool = False,
    rtol: float = 1e-11,
    atol: float = 1e-12,
    max_step: float | None = None,
    time_breakpoints=None,
) -> BoundsResult:
    """Bounds that switch lines as they cross sub-interval boundaries (eqs. 2.10-2.30).

    Parameters
    ----------
    curve : ResistanceCurve or callable
        Resistance R(u) [N] of speed [m/s].
    breakpoints : array_like
        Strictly increasing speeds [m/s], at least two; sub-interval k is
        ``[breakpoints[k], breakpoints[k+1]]``. The paper's (2.10) is ``[1.2, 2, 4]``
        (visited as [2, 4] -> [1.2, 2] -> [2, 4]).
    thrust : Polynomial, numpy.poly1d, float or callable
        Net surge force T(t) [N], as in :func:`bounding_solutions`. (``forcing=`` is a
        deprecated alias.)
    t : array_like
        Output times [s], each >= ``t0``.
    u0 : float
        Initial speed [m/s] of both bounds, inside the range. (``initial_speed=`` is a
        deprecated alias.)
    t0 : float, default 0
        Initial time [s].
    mass : float, default 1
        Surge mass ``m`` [kg].
    method : {"auto", "closed", "numerical"}
        As in :func:`bounding_solutions`.
    rtol : float, default 1e-11
        Relative tolerance [-] of the engine (numerical method only).
    atol : float, default 1e-12
        Absolute tolerance [m/s] of the engine (numerical method only).
    max_step : float, optional
        Largest integration step [s]; its default and what it guarantees are those of
        :func:`bounding_solutions`.
    time_breakpoints : array_like, optional
        Times [s] at which the thrust may jump, as in :func:`bounding_solutions`.
    extrapolate : bool, default False
        After a bound leaves ``[breakpoints[0], breakpoints[-1]]``: NaN (False) or the
        edge sub-interval's lines (True). Either way the exit is reported.

    Returns
    -------
    BoundsResult
        Switching times in ``lower_switch_times``/``upper_switch_times``, per-segment
        constants in ``lower_constants``/``upper_constants``.

    Notes
    -----
    Each bound switches at its own crossing time: the paper's secant solution leaves
    [2, 4] at t = 0.269766 s, its tangent solution at 0.328201 s (eq. 2.22). A bound at a
    breakpoint moves to the side its new lines push it to. If the lines on both sides
    push it back onto the breakpoint (possible when the lines jump there, e.g. the
    tangents of a convex curve), it is held on the breakpoint, a sliding mode that
    remains a valid bound, until the force lets it leave.
    """
    curve = as_curve(curve)
    p = check_finite("breakpoints", breakpoints)
    if p.ndim != 1 or p.size < 2:
        raise ParameterError(
            f"breakpoints must be a 1-D array of at least 2 speeds [m/s], got {breakpoints!r}"
        )
    check_increasing("breakpoints", p)
    lins = [linearize(curve, p[k], p[k + 1]) for k in range(p.size - 1)]
    return track_bounds(
        lins, thrust, t, u0, t0=t0, mass=mass, method=method,
        extrapolate=extrapolate, rtol=rtol, atol=atol, max_step=max_step,
        time_breakpoints=time_breakpoints,
    )
