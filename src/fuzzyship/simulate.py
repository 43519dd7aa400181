"""Trajectories of the surge model with their guaranteed bounds.

:func:`simulate` integrates three speeds at once, vectorised over scenarios:

* ``nominal``: ``m du/dt = T - R_nom(u)``, the Takagi-Sugeno blend of midlines;
* ``lower``: ``m du/dt = T - R_hi(u)``, more resistance, so a lower speed;
* ``upper``: ``m du/dt = T - R_lo(u)``, less resistance, so a higher speed.

By the comparison principle ``lower <= u_true <= upper`` while both bounds stay inside
the model's speed range, where ``R_lo <= R <= R_hi``; this holds for thrust that
depends on speed too (a propeller, a speed controller), since all three see the same
``T(t, u)`` at equal speed. A bound that leaves the range is reported in
``result.exits`` and by a :class:`~fuzzyship.errors.DomainWarning` (or a
:class:`~fuzzyship.errors.DomainError` with ``on_exit="raise"``); it is never
extrapolated silently.

Integration is adaptive Dormand-Prince 5(4) (:data:`RTOL`, or ``rtol=``). Thrust
given as constants or samples lets every trajectory keep its own clock and step size
(:func:`_integrate_per_scenario`); callables share one step across the batch
(:func:`_integrate_common`). Steps end at the corners of sampled programmes and at the
kinks of the blend (rule nodes, membership corners), where a straddling step would
lose its order. The embedded error estimates, plus an interpolation term for outputs
between step ends, are accumulated, scaled by :data:`MARGIN_SAFETY` and reported as
``result.numerical_margin``; the bounds are widened outward by it. It is an estimate,
not an interval-arithmetic proof: the enclosure is checked against tight ``solve_ivp``
references in the tests and in ``benchmarks/stress.py``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import integrate

from .errors import DomainError, DomainWarning, ParameterError, check_finite, check_increasing
from .propulsion import rpm_to_rev_per_s

__all__ = ["simulate", "SimulationResult", "DomainExit", "rk4_step", "STEP_RATE"]

#: Largest ``h * a_max / m`` of one integration step.
STEP_RATE = 0.1

# Dormand-Prince 5(4) tableau (Hairer, Norsett & Wanner, Table 5.2).
_C = (0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0)
_A = (
    (),
    (1 / 5,),
    (3 / 40, 9 / 40),
    (44 / 45, -56 / 15, 32 / 9),
    (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
    (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656),
    (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84),
)
_B5 = (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0)
_B4 = (5179 / 57600, 0.0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40)
_E = tuple(b5 - b4 for b5, b4 in zip(_B5, _B4, strict=True))

#: Which blended resistance drives each trajectory (see fuzzyship.model.LINES).
_TRAJECTORIES = (("nominal", 0), ("lower", 1), ("upper", 2))


@dataclass(frozen=True)
class DomainExit:
    """A trajectory left the speed range where its lines bound R(u)."""

    scenario: int  # index into u0 (0 for a scalar run)
    trajectory: str  # 'lower', 'upper' or 'nominal'
    # when it crossed the range's end [s]: interpolated within the integration step
    # that left, which may lie between two output times
    time: float
    speed: float  # the first computed speed outside the range [m/s]

    def __str__(self):
        return (
            f"{self.trajectory} speed of scenario {self.scenario} left the speed range at "
            f"t = {self.time:.6g} s (u = {self.speed:.6g} m/s)"
        )


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Speeds [m/s] over time [s] with guaranteed bounds.

    Arrays have shape ``(len(t),)`` for a scalar ``u0`` and ``(n, len(t))`` for
    ``u0`` of shape ``(n,)``.

    Attributes
    ----------
    t : ndarray
        Output times [s].
    nominal, lower, upper : ndarray
        Nominal TS speed and its guaranteed bounds [m/s] (widened by
        :attr:`numerical_margin`).
    band : ndarray
        A-priori band ``g/s (1 - exp(-s (t - t0)/m))`` [m/s] over ``t``, known before
        simulating (valid for thrust that does not grow with speed).
    reference : ndarray or None
        Exact non-linear speed from ``solve_ivp`` (``reference=True``).
    exits : tuple of DomainExit
        Every trajectory that left the speed range; empty when all bounds hold.
    numerical_margin : ndarray
        Accumulated integration-error estimate [m/s] by which the bounds were widened.
    """

    t: np.ndarray
    nominal: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    band: np.ndarray
    reference: np.ndarray | None
    exits: tuple[DomainExit, ...]
    numerical_margin: np.ndarray
    model: object

    @property
    def ok(self) -> bool:
        """True when no bound left the speed range: the enclosure is guaranteed."""
        return not any(e.trajectory in ("lower", "upper") for e in self.exits)

    @property
    def valid(self) -> np.ndarray:
        """Boolean mask, same shape as :attr:`nominal`: True where both bounds hold."""
        lo, hi = self.model.speed_range
        inside = (self.lower >= lo) & (self.upper <= hi) & (self.lower <= hi) & (self.upper >= lo)
        # a bound may leave and come back between two output times: the integrator
        # reports that in exits, and nothing from then on is guaranteed
        inside = np.atleast_2d(inside).copy()
        for e in self.exits:
            if e.trajectory in ("lower", "upper"):
                inside[e.scenario, self.t > e.time] = False
        inside = inside.reshape(np.shape(self.lower))
        # once a bound has left, later points are not guaranteed even if it came back
        return np.logical_and.accumulate(inside, axis=-1)

    @property
    def width(self) -> np.ndarray:
        """``upper - lower`` [m/s]."""
        return self.upper - self.lower

    @property
    def nominal_error(self) -> np.ndarray:
        """``nominal - reference`` [m/s]; needs ``reference=True``."""
        if self.reference is None:
            raise ParameterError("run simulate(..., reference=True) to get nominal_error")
        return self.nominal - self.reference

    def regime_time(self) -> dict[str, float]:
        """Seconds the nominal speed spends in each regime (largest weight) [s]."""
        model = self.model
        lo, hi = model.speed_range
        u = np.clip(np.atleast_2d(self.nominal), lo, hi)
        dt = np.diff(self.t)
        # each interval is attributed to the regime dominant at its start
        w = model.regime_weights(u[:, :-1])
        dominant = np.argmax(w, axis=0)
        return {
            r.name: float(np.sum(np.where(dominant == i, dt, 0.0)) / u.shape[0])
            for i, r in enumerate(model.regimes)
        }

    def plot(self, ax=None, **kwargs):
        """Plot the trajectories with their bands; see :func:`fuzzyship.plot.plot_simulation`."""
        from .plot import plot_simulation

        return plot_simulation(self, ax=ax, **kwargs)


# -- inputs ---------------------------------------------------------------------


def _check_times(t) -> np.ndarray:
    if t is None:
        raise ParameterError("t is required: an increasing array of output times [s]")
    t = check_finite("t", t)
    if t.ndim != 1 or len(t) < 2:
        raise ParameterError(f"t must be a 1-D array of at least 2 times [s], got shape {t.shape}")
    check_increasing("t", t)
    return t


class _Forcing:
    """Thrust [N] as the integrator needs it: ``forcing(t, u)`` with ``u`` of shape
    ``(k, n)`` (k trajectories of n scenarios) returns shape ``(k, n)``.

    ``kinks`` are times at which the thrust's time derivative may jump (corners of a
    sampled programme); integration steps end there so that no step straddles one.
    """

    def __init__(self, *, const=None, samples=None, t=None, fn=None, scalar=False, kinks=(),
                 propeller=None, shaft=None):
        self.const, self.samples, self.t, self.fn = const, samples, t, fn
        self.scalar = scalar
        self.kinks = np.asarray(kinks, dtype=float)
        # propeller thrust from a shaft-speed programme that is itself a _Forcing
        self.propeller, self.shaft = propeller, shaft
        self._uniform = False
        if t is not None and len(t) > 2:
            dt = np.diff(t)
            self._uniform = bool(np.all(np.abs(dt - dt[0]) <= 1e-12 * abs(dt[0])))
            self._inv_dt = 1.0 / dt[0]

    @property
    def per_scenario(self) -> bool:
        """True when the thrust can be evaluated at a different time per scenario."""
        if self.propeller is not None:
            return self.shaft.per_scenario
        return self.fn is None

    def values_at(self, tt, rows):
        """Programme values at per-scenario times ``tt`` for scenarios ``rows``."""
        if self.const is not None:
            c = np.asarray(self.const, dtype=float)
            return np.broadcast_to(c if c.ndim == 0 else c[rows], np.shape(rows))
        t = self.t
        arr = np.atleast_2d(self.samples)
        r = rows if arr.shape[0] > 1 else 0
        if self._uniform:  # index by arithmetic: searchsorted dominated batch runs
            k = np.clip(((tt - t[0]) * self._inv_dt).astype(np.intp), 0, len(t) - 2)
            k -= tt < t[k]  # round-off at a sample time
            k = np.maximum(k, 0)
        else:
            k = np.clip(np.searchsorted(t, tt, side="right") - 1, 0, len(t) - 2)
        lam = (tt - t[k]) / (t[k + 1] - t[k])
        a, b = arr[r, k], arr[r, k + 1]
        return np.clip((1 - lam) * a + lam * b, np.minimum(a, b), np.maximum(a, b))

    def at(self, tt, uu, rows):
        """Thrust [N], shape ``uu.shape``, at times ``tt`` (one per scenario in ``rows``)."""
        if self.propeller is not None:
            return self.propeller.net_thrust(uu, self.shaft.values_at(tt, rows))
        return np.broadcast_to(self.values_at(tt, rows), uu.shape)

    def sample(self, tt):
        t, arr = self.t, self.samples
        k = int(np.clip(np.searchsorted(t, tt, side="right") - 1, 0, len(t) - 2))
        lam = (tt - t[k]) / (t[k + 1] - t[k])
        a, b = arr[..., k], arr[..., k + 1]
        # clipped to the two samples: rounding must not overshoot (e.g. past max rpm)
        return np.clip((1 - lam) * a + lam * b, np.minimum(a, b), np.maximum(a, b))

    def __call__(self, tt, uu):
        if self.const is not None:
            return np.broadcast_to(self.const, uu.shape)
        if self.fn is None:
            return np.broadcast_to(self.sample(tt), uu.shape)
        out = np.empty_like(uu)
        for i, row in enumerate(uu):
            out[i] = _evaluate_thrust(self.fn, tt, float(row[0]) if self.scalar else row,
                                      () if self.scalar else row.shape)
        return out


def _kinks(t, arr) -> np.ndarray:
    """Sample times where a piecewise-linear programme changes slope."""
    arr = np.atleast_2d(arr)
    if arr.shape[-1] < 3:
        return np.empty(0)
    slope = np.diff(arr, axis=-1) / np.diff(t)
    jump = np.abs(np.diff(slope, axis=-1))
    scale = np.max(np.abs(slope)) + 1e-300
    return t[1:-1][np.any(jump > 1e-12 * scale, axis=0)]


def _thrust_forcing(thrust, t: np.ndarray, n: int | None) -> _Forcing:
    """Turn a constant, a sampled programme or a callable into a :class:`_Forcing`.

    Samples over ``t`` are joined linearly in time.
    """
    if callable(thrust):
        return _Forcing(fn=thrust, scalar=n is None)
    if thrust is None:
        raise ParameterError("give thrust [N] (constant, array over t or callable f(t, u))")
    arr = check_finite("thrust", thrust)
    nt = len(t)
    if arr.ndim == 0:
        return _Forcing(const=float(arr))
    if n is None:
        if arr.shape == (nt,):
            return _Forcing(samples=arr, t=t, kinks=_kinks(t, arr))
        raise ParameterError(
            f"thrust for a scalar u0 must be a number or have shape ({nt},) like t, "
            f"got shape {arr.shape}"
        )
    if arr.shape == (n,):
        return _Forcing(const=arr)
    if arr.ndim == 2 and arr.shape[1] == nt and arr.shape[0] in (1, n):
        return _Forcing(samples=arr, t=t, kinks=_kinks(t, arr))
    raise ParameterError(
        f"thrust for u0 of shape ({n},) must be a number, shape ({n},) or ({n}, {nt}) "
        f"(or (1, {nt}) for one programme shared by all), got shape {arr.shape}"
    )


def _shaft_forcing(model, rpm, t, n: int | None) -> _Forcing:
    """Propeller thrust from a shaft-speed programme [rev/min] (state feedback in u)."""
    if model.propeller is None:
        raise ParameterError(f"model {model.name!r} has no propeller, so it cannot take rpm")
    prop = model.propeller
    if callable(rpm):
        def n_of_t(tt):
            return rpm_to_rev_per_s(np.asarray(rpm(tt), dtype=float))

        def thrust(tt, u):
            return prop.net_thrust(u, n_of_t(tt))

        shaft = _Forcing(fn=n_of_t)
        return _Forcing(fn=thrust, scalar=n is None, propeller=prop, shaft=shaft)
    arr = check_finite("rpm", rpm)
    if arr.ndim == 0 or (n is not None and arr.shape == (n,)):
        shaft = _Forcing(const=rpm_to_rev_per_s(arr))
    elif arr.shape[-1] == len(t) and (arr.ndim == 1 if n is None else
                                      arr.ndim == 2 and arr.shape[0] in (1, n)):
        shaft = _Forcing(samples=rpm_to_rev_per_s(arr), t=t, kinks=_kinks(t, arr))
    else:
        raise ParameterError(
            f"rpm must be a number, an array over t (last axis {len(t)}) or a callable, "
            f"got shape {arr.shape}"
        )
    n_of_t = shaft.sample if shaft.const is None else (lambda tt: shaft.const)

    def thrust(tt, u):
        return prop.net_thrust(u, n_of_t(tt))

    return _Forcing(fn=thrust, scalar=n is None, kinks=shaft.kinks, propeller=prop, shaft=shaft)


def _evaluate_thrust(f, tt, u, shape):
    value = np.asarray(f(tt, u), dtype=float)
    try:
        value = np.broadcast_to(value, shape)
    except ValueError:
        raise ParameterError(
            f"thrust callable returned shape {value.shape} at t = {float(tt)!r} s; expected a "
            "number "
            f"or shape {shape} like u"
        ) from None
    if not np.all(np.isfinite(value)):
        raise ParameterError(
            f"thrust callable returned a non-finite value at t = {float(tt)!r} s: "
            f"{value.ravel()[:3].tolist()!r}"
        )
    return value


# -- integration ----------------------------------------------------------------


def _substeps(model, dt: float) -> int:
    return max(1, math.ceil(dt * model._max_slope / model.total_mass / STEP_RATE))


def rk4_step(model, u, thrust, dt: float, line_index: int):
    """One side-effect-free step of ``m du/dt = T - R_line(u)`` by classical RK4.

    ``thrust`` [N] is held constant over the step. Scalar inputs take a pure-Python
    path; arrays are vectorised (broadcast).
    """
    if np.ndim(u) == 0 and np.ndim(thrust) == 0:
        return model._scalar_step(float(u), float(thrust), float(dt), line_index)
    m = model.total_mass
    ns = _substeps(model, dt)
    h = dt / ns
    uu = model._check_speed(u)
    T = check_finite("thrust", thrust)
    uu, T = np.broadcast_arrays(uu, T)
    uu = uu.astype(float)
    blend = model._blend
    for _ in range(ns):
        k1 = (T - blend(uu, line_index)) / m
        k2 = (T - blend(uu + 0.5 * h * k1, line_index)) / m
        k3 = (T - blend(uu + 0.5 * h * k2, line_index)) / m
        k4 = (T - blend(uu + h * k3, line_index)) / m
        uu = uu + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return uu


def _reference(model, forcing: _Forcing, t, u0):
    """Exact non-linear speeds by solve_ivp (DOP853, rtol 1e-11), all scenarios at once.

    The scenarios are decoupled, so one system of ``n`` equations is solved; the error
    control then follows the most demanding scenario. The solve restarts at every
    corner of a sampled thrust programme, so no step straddles one.
    """
    curve = model.curve
    m = model.total_mass
    lo, hi = curve.domain
    scale = max(1.0, *(abs(x) for x in model.speed_range))
    # trial stages may step a little past a table's end: evaluate R at the end there,
    # and let the event below decide whether the solution itself left
    def rhs(tt, y):
        return (forcing(tt, y[None, :])[0] - curve(np.clip(y, lo, hi))) / m

    slack = 1e-9 * scale  # a start exactly at the end is inside

    def leave(tt, y):
        return float(np.min(np.minimum(y - lo, hi - y))) + slack

    leave.terminal = True
    leave.direction = -1
    bounded = math.isfinite(lo) or math.isfinite(hi)
    corners = forcing.kinks[(forcing.kinks > t[0]) & (forcing.kinks < t[-1])]
    edges = np.concatenate([[t[0]], np.unique(corners), [t[-1]]])
    out = np.empty((len(u0), len(t)))
    out[:, 0] = u0
    y0 = np.asarray(u0, dtype=float)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        inside = (t > a) & (t <= b)
        sol = integrate.solve_ivp(
            rhs, (a, b), y0, method="DOP853", t_eval=t[inside] if inside.any() else None,
            rtol=1e-11, atol=1e-13 * scale, events=leave if bounded else None,
            dense_output=not inside.any(),
        )
        if sol.status != 0 or (inside.any() and sol.y.shape[1] != int(inside.sum())):
            fired = sol.t_events[0] if sol.t_events else []
            when = float(fired[0]) if len(fired) else float(sol.t[-1]) if len(sol.t) else a
            raise DomainError(
                f"the exact reference left the resistance curve's domain [{lo!r}, {hi!r}] "
                f"m/s at t = {when!r} s; tables are not extrapolated, so shorten t or "
                "change the thrust"
            )
        if inside.any():
            out[:, inside] = sol.y
        y0 = sol.y[:, -1] if inside.any() and sol.t[-1] == b else sol.sol(b)
    return out


def _find_exits(t, arrays: dict, speed_range, step_exits=None) -> list[DomainExit]:
    """First time each trajectory is outside the range: at an output time, or at an
    integration step's end between outputs (``step_exits[name] = (times, speeds)``)."""
    lo, hi = speed_range
    tol = _range_tolerance(speed_range)
    exits = []
    for name, arr in arrays.items():
        outside = (arr < lo - tol) | (arr > hi + tol)
        first = {}
        for i in np.flatnonzero(outside.any(axis=1)):
            k = int(np.argmax(outside[i]))
            first[int(i)] = (float(t[k]), float(arr[i, k]))
        if step_exits is not None and name in step_exits:
            times, speeds = step_exits[name]
            for i in np.flatnonzero(np.isfinite(times)):
                if int(i) not in first or times[i] < first[int(i)][0]:
                    first[int(i)] = (float(times[i]), float(speeds[i]))
        exits += [DomainExit(i, name, tt, uu) for i, (tt, uu) in sorted(first.items())]
    return exits


def _crossing_time(t0, h, u_old, u_new, lo, hi):
    """When a step from ``u_old`` (inside) to ``u_new`` (outside) crossed the range's
    end, by linear interpolation within the step [s]."""
    edge = np.where(u_new > hi, hi, lo)
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.clip(np.nan_to_num((edge - u_old) / (u_new - u_old), nan=1.0), 0.0, 1.0)
    return t0 + h * frac


def _range_tolerance(speed_range) -> float:
    return 1e-12 * max(1.0, *(abs(x) for x in speed_range))


def simulate(
    model,
    thrust=None,
    t=None,
    u0=None,
    *,
    rpm=None,
    reference: bool = False,
    on_exit: str = "warn",
    rtol: float = None,
) -> SimulationResult:
    """Simulate the surge model: nominal speed with guaranteed lower/upper bounds.

    Parameters
    ----------
    model : SurgeModel
    thrust : float, array_like or callable ``f(t, u)``
        Net surge force [N]: a constant; samples over ``t`` (shape ``(len(t),)``, or
        ``(n, len(t))`` / ``(1, len(t))`` for ``n`` scenarios), joined linearly; a
        constant per scenario (shape ``(n,)``); or a callable of time [s] and speed
        [m/s] for state feedback, returning a number or an array shaped like ``u``.
    t : array_like
        Output times [s], strictly increasing.
    u0 : float or array_like
        Initial speed(s) [m/s], inside the speed range; shape ``(n,)`` runs ``n``
        scenarios at once.
    rpm : float, array_like or callable, optional
        Shaft speed [rev/min] instead of ``thrust``; needs ``model.propeller``.
    reference : bool
        Also solve the exact non-linear model with ``solve_ivp`` (DOP853, rtol 1e-11).
    rtol : float, optional
        Relative tolerance of the integrator (default :data:`RTOL`, 1e-9). At any value
        the bounds are widened by the accumulated error estimate (times
        :data:`MARGIN_SAFETY`); a looser tolerance is faster and widens them a little.
    on_exit : {'warn', 'raise'}
        What to do when a bound leaves the speed range: a
        :class:`~fuzzyship.errors.DomainWarning` plus ``result.exits``, or a
        :class:`~fuzzyship.errors.DomainError`.

    Returns
    -------
    SimulationResult
    """
    if on_exit not in ("warn", "raise"):
        raise ParameterError(f"on_exit must be 'warn' or 'raise', got {on_exit!r}")
    t = _check_times(t)
    if u0 is None:
        raise ParameterError("u0 is required: the initial speed(s) [m/s]")
    u0 = model._check_speed(u0, "u0")
    scalar = u0.ndim == 0
    if u0.ndim > 1:
        raise ParameterError(f"u0 must be a number or a 1-D array, got shape {u0.shape}")
    n = None if scalar else len(u0)
    if rpm is not None:
        if thrust is not None:
            raise ParameterError("give either thrust or rpm, not both")
        forcing = _shaft_forcing(model, rpm, t, n)
    else:
        forcing = _thrust_forcing(thrust, t, n)
    u_start = np.atleast_1d(u0).astype(float)

    u3 = np.stack([u_start] * 3)
    lines = [line for _, line in _TRAJECTORIES]
    speeds, errs, (exit_t, exit_u) = _integrate(model, forcing, t, u3, lines, _check_rtol(rtol))
    nominal, lower, upper = speeds
    # error estimates are estimates: widen by a safety factor (measured worst excess of
    # the true error over the unscaled estimate: about 3x, at the 1e-10 m/s level)
    errs = MARGIN_SAFETY * errs
    margin = np.maximum(errs[1], errs[2])
    # The common margin must not push a bound out of the range when its own error keeps
    # it inside (u0 = lo at rest, say): the exact bounding speed, and with it the true
    # speed, then lies in the range, so the range's end is itself a rigorous bound.
    lo, hi = model.speed_range
    lower = np.where(lower - errs[1] >= lo, np.maximum(lower - margin, lo), lower - margin)
    upper = np.where(upper + errs[2] <= hi, np.minimum(upper + margin, hi), upper + margin)
    ref = _reference(model, forcing, t, u_start) if reference else None
    arrays = {"lower": lower, "upper": upper, "nominal": nominal}
    step_exits = {name: (exit_t[i], exit_u[i]) for i, (name, _) in enumerate(_TRAJECTORIES)}
    exits = _find_exits(t, arrays, model.speed_range, step_exits)
    if exits:
        bound_exits = [e for e in exits if e.trajectory != "nominal"]
        message = "; ".join(str(e) for e in exits[:3]) + (
            f"; and {len(exits) - 3} more" if len(exits) > 3 else ""
        )
        message += (
            f". Speeds outside speed_range {list(model.speed_range)} m/s are not bounded "
            "(see result.exits and result.valid)"
        )
        if on_exit == "raise" and bound_exits:
            raise DomainError(message)
        warnings.warn(message, DomainWarning, stacklevel=3)
    band = model.band(t, t0=t[0])

    def shape(a):
        return a[0] if scalar else a

    return SimulationResult(
        t=t,
        nominal=shape(nominal),
        lower=shape(lower),
        upper=shape(upper),
        band=band,
        reference=None if ref is None else shape(ref),
        exits=tuple(exits),
        numerical_margin=shape(margin),
        model=model,
    )


#: Relative and absolute (per m/s of the range) error tolerances of the integrator.
RTOL = 1e-9
ATOL = 1e-12

#: Factor on the accumulated error estimates that widen the bounds.
MARGIN_SAFETY = 10.0

#: Most integration steps one run may take before it is refused as too stiff or long.
MAX_STEPS = 200_000

# Shampine's continuous extension of Dormand-Prince (as in scipy's RK45): the dense
# output over a step is u + h * sum_i k_i * (P[i] @ [x, x^2, x^3, x^4]).
_P = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
])


def _check_rtol(rtol):
    if rtol is None:
        return RTOL
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float)) or not 1e-13 <= rtol <= 1e-3:
        raise ParameterError(f"rtol must be a number in [1e-13, 1e-3], got {rtol!r}")
    return float(rtol)


def _dp_step(rhs, t0, u, h, k1):
    """One Dormand-Prince 5(4) step from ``(t0, u)`` with ``k1 = rhs(t0, u)``.

    ``t0`` and ``h`` may be arrays (one clock per trajectory). Returns the seven
    stage derivatives, the 5th-order solution (the last stage is evaluated there:
    first same as last) and the absolute embedded error estimate.
    """
    ks = [k1]
    for stage in range(1, 7):
        ui = u
        for a, kk in zip(_A[stage], ks, strict=True):
            if a:
                ui = ui + (h * a) * kk
        ks.append(rhs(t0 + _C[stage] * h, ui))
    err = np.abs(h * sum(e * kk for e, kk in zip(_E, ks, strict=True) if e))
    return ks, ui, err


def _kink_fraction(kinks, u_old, u_new):
    """Fraction of a step at which each trajectory first reaches a kink speed of the
    blend (a node or membership corner), or 1 where it crosses none.

    A step that straddles such a kink loses its order and its embedded error estimate
    becomes unreliable, so steps are cut to end at the kink. Kinks within 1 % of either
    end of a step are let through: the straddled part is then negligible.
    """
    if kinks.size == 0:  # e.g. one rule: the blend is a single line
        return np.ones(np.shape(u_old))
    up = u_new > u_old
    i = np.searchsorted(kinks, u_old, side="right")
    j = np.searchsorted(kinks, u_old, side="left") - 1
    kap = np.where(up, kinks[np.minimum(i, kinks.size - 1)], kinks[np.maximum(j, 0)])
    valid = np.where(up, i < kinks.size, j >= 0)
    du = u_new - u_old
    with np.errstate(divide="ignore", invalid="ignore"):
        theta = np.where(valid & (du != 0), (kap - u_old) / du, np.inf)
    theta = np.where((theta > 0.01) & (theta < 0.99), theta, 1.0)
    return theta


#: Real-axis stability limit of explicit Dormand-Prince 5(4): ``h * |lambda| <= 3.3``.
_STABILITY = 3.3


def _check_stiffness(model, t) -> None:
    """Refuse up front a horizon the explicit integrator cannot cover in MAX_STEPS.

    Near the fastest rule the step is capped by stability at ``3.3 m / a_max``, so
    ``horizon * a_max / (3.3 m)`` steps estimate the cost. Without this check a stiff
    model (a tiny mass) would grind through MAX_STEPS steps, minutes, before refusing.
    """
    m = model.total_mass
    horizon = float(t[-1] - t[0])
    estimate = horizon * model._max_slope / (_STABILITY * m)
    if estimate > MAX_STEPS:
        raise ParameterError(
            f"integration would need more than {MAX_STEPS} steps (about {estimate:.3g}) over "
            f"[{float(t[0])!r}, {float(t[-1])!r}] s: the dynamics are too fast for this "
            f"horizon (time constant about {m / model._max_slope:.3g} s, mass {m!r} kg). "
            f"Shorten t to at most {_STABILITY * MAX_STEPS * m / model._max_slope:.3g} s or "
            "check the mass"
        )


def _integrate(model, forcing: _Forcing, t, u0, lines, rtol=RTOL):
    """Dispatch: per-scenario steps when the thrust allows it, one common step else."""
    _check_stiffness(model, t)
    if forcing.per_scenario:
        return _integrate_per_scenario(model, forcing, t, u0, lines, rtol)
    return _integrate_common(model, forcing, t, u0, lines, rtol)


def _integrate_per_scenario(model, forcing: _Forcing, t, u0, lines, rtol=RTOL):
    """Adaptive Dormand-Prince 5(4) with a clock and a step size for every trajectory.

    All ``k * n`` trajectories (k line families of n scenarios) are independent
    equations and are integrated as such: each one's steps depend on it alone, so a
    batch gives exactly the speeds of the same scenarios run one by one. Steps end at
    the thrust programme's corners, and are aimed just past the next kink of the blend
    in the direction of motion (so they do not straddle it; see :func:`_kink_fraction`).
    Outputs come from the continuous extension. Only thrust given as constants or
    samples (or rpm so given) can be evaluated at a different time per trajectory;
    callables go through :func:`_integrate_common`.
    """
    m = model.total_mass
    k, n = u0.shape
    nt = len(t)
    size = k * n
    line_of = np.repeat(np.asarray(lines, dtype=np.intp), n)  # line family of element e
    scenario_of = np.tile(np.arange(n), k)  # scenario of element e
    blend = model._blend
    kinks = model._kink_speeds
    lo, hi = model.speed_range
    atol = ATOL * max(1.0, abs(lo), abs(hi))
    t_end = float(t[-1])
    # Steps end at the programme's corners and at t_end; outputs between step ends come
    # from the continuous extension, whose own error the step's embedded estimate does
    # not cover, so each output's margin adds |dense - cubic Hermite| (see below).
    stops = np.unique(np.concatenate(
        [forcing.kinks[(forcing.kinks > t[0]) & (forcing.kinks < t_end)],
         [t_end]]))

    def rhs(tt, uu, e):
        return (forcing.at(tt, uu, scenario_of[e]) - blend(uu, line_of[e])) / m

    out = np.empty((size, nt))
    err_out = np.zeros((size, nt))
    u = u0.astype(float).reshape(size).copy()
    out[:, 0] = u
    acc = np.zeros(size)
    # first step end outside the range, per trajectory (exits between output times)
    tol = _range_tolerance(model.speed_range)
    exit_t, exit_u = np.full(size, np.inf), np.zeros(size)
    tc = np.full(size, float(t[0]))
    h = np.full(size, min(STEP_RATE * m / model._max_slope, t_end - t[0]))
    nxt = np.ones(size, dtype=np.intp)  # next output index of each trajectory
    active = np.arange(size)
    k1 = rhs(tc, u, active)
    steps = 0
    while active.size:
        steps += 1
        if steps > MAX_STEPS:
            raise ParameterError(
                f"integration needed more than {MAX_STEPS} steps before t = {t_end!r} s: the "
                f"dynamics are too fast for this horizon (time constant about "
                f"{m / model._max_slope:.3g} s). Shorten t or check the mass"
            )
        ua, ta, ha, k1a = u[active], tc[active], h[active], k1[active]
        t_stop = stops[np.searchsorted(stops, ta, side="right")]
        # snap to the stop when the sliver left would be tiny against the step or
        # below the time's resolution; never by an absolute 1e-12 s, which would pin
        # the step at a stop nearer than that and livelock on rejection
        hit = ta + ha * (1.0 + 1e-9) >= t_stop - 1e-15 * np.abs(t_stop)
        ha = np.where(hit, t_stop - ta, ha)
        ks, u_new, err = _dp_step(lambda tt, uu, e=active: rhs(tt, uu, e), ta, ua, ha, k1a)
        ratio = err / (atol + rtol * np.maximum(np.abs(ua), np.abs(u_new)))
        cut = _kink_fraction(kinks, ua, u_new) if kinks.size else np.ones_like(ua)
        ok = (ratio <= 1.0) & (cut >= 1.0)
        factor = np.where(ratio == 0, 5.0,
                          np.clip(0.9 * np.maximum(ratio, 1e-300) ** -0.2, 0.2, 5.0))
        factor = np.where(cut < 1.0, np.minimum(factor, cut * 1.001), factor)
        h_next = ha * factor
        if np.any(ok):
            sel = active[ok]
            t_new = np.where(hit[ok], t_stop[ok], ta[ok] + ha[ok])
            last = np.searchsorted(t, t_new, side="right")
            last[t_new >= t_end] = nt
            count = last - nxt[sel]
            if np.any(count > 0):
                # every (trajectory, output time) pair inside its accepted step, at once
                which = np.repeat(np.arange(sel.size), count)
                offset = np.arange(which.size) - np.repeat(np.cumsum(count) - count, count)
                idx = nxt[sel][which] + offset
                hh = ha[ok][which]
                x = (t[idx] - ta[ok][which]) / hh
                q = _P.T @ np.stack([kk[ok] for kk in ks])  # (4, accepted)
                qs = q[:, which]
                flat = sel[which] * nt + idx
                u0w, u1w = ua[ok][which], u_new[ok][which]
                dense = u0w + hh * x * (qs[0] + x * (qs[1] + x * (qs[2] + x * qs[3])))
                # a cubic Hermite interpolant through both ends is an order lower than
                # the continuous extension; their difference bounds its error
                x2, x3 = x * x, x * x * x
                hermite = ((2 * x3 - 3 * x2 + 1) * u0w + (x3 - 2 * x2 + x) * hh * ks[0][ok][which]
                           + (3 * x2 - 2 * x3) * u1w + (x3 - x2) * hh * ks[6][ok][which])
                out.ravel()[flat] = dense
                err_out.ravel()[flat] = (acc[sel] + err[ok])[which] + np.abs(dense - hermite)
            nxt[sel] = np.maximum(nxt[sel], last)
            acc[sel] += err[ok]
            gone = ((u_new[ok] < lo - tol) | (u_new[ok] > hi + tol)) & np.isinf(exit_t[sel])
            if np.any(gone):
                exit_t[sel[gone]] = _crossing_time(ta[ok][gone], ha[ok][gone], ua[ok][gone],
                                                   u_new[ok][gone], lo, hi)
                exit_u[sel[gone]] = u_new[ok][gone]
            u[sel] = u_new[ok]
            k1[sel] = ks[6][ok]
            tc[sel] = t_new
            if kinks.size:
                # aim the next step just past the next kink ahead, rather than
                # discovering it by a rejected step
                k_new = k1[sel]
                up = k_new > 0
                i = np.searchsorted(kinks, u[sel], side="right")
                j = np.searchsorted(kinks, u[sel], side="left") - 1
                has = np.where(up, i < kinks.size, j >= 0) & (k_new != 0)
                kap = np.where(up, kinks[np.minimum(i, kinks.size - 1)], kinks[np.maximum(j, 0)])
                with np.errstate(divide="ignore", invalid="ignore"):
                    reach = np.where(has, (kap - u[sel]) / k_new * 1.001, np.inf)
                h_sel = h_next[ok]
                h_next[ok] = np.where((reach > 0) & (reach < h_sel), reach, h_sel)
        h[active] = h_next
        active = active[tc[active] < t_end]
    return (out.reshape(k, n, nt), err_out.reshape(k, n, nt),
            (exit_t.reshape(k, n), exit_u.reshape(k, n)))


def _integrate_common(model, forcing: _Forcing, t, u0, lines, rtol=RTOL):
    """Adaptive Dormand-Prince 5(4) for ``m du/dt = T(t, u) - R_line(u)``, batched.

    ``u0`` has shape ``(k, n)``; row ``i`` uses line family ``lines[i]``. One step size
    serves the whole batch, controlled by the worst element (``rtol``, ``ATOL``);
    steps end at every kink of the thrust programme and outputs come from the
    continuous extension. Returns the speeds ``(k, n, len(t))`` and the accumulated
    absolute embedded error estimates of the same shape.
    """
    m = model.total_mass
    k, n = u0.shape
    nt = len(t)
    line_index = np.asarray(lines)[:, None]
    blend = model._blend
    lo, hi = model.speed_range
    atol = ATOL * max(1.0, abs(lo), abs(hi))

    def rhs(tt, uu):
        return (forcing(tt, uu) - blend(uu, line_index)) / m

    out = np.empty((k, n, nt))
    err_out = np.zeros((k, n, nt))
    out[..., 0] = u0
    u = u0.astype(float).copy()
    acc = np.zeros_like(u)
    tol = _range_tolerance(model.speed_range)
    exit_t, exit_u = np.full(u.shape, np.inf), np.zeros(u.shape)
    t_end = float(t[-1])
    # every output time ends a step (see _integrate_per_scenario)
    corners = forcing.kinks[(forcing.kinks > t[0]) & (forcing.kinks < t_end)]
    stops = np.unique(np.concatenate([corners,
                                      t[1:]]))
    tc = float(t[0])
    h = min(STEP_RATE * m / model._max_slope, t_end - tc)
    k1 = rhs(tc, u)
    j, stop, steps = 1, 0, 0
    while tc < t_end:
        steps += 1
        if steps > MAX_STEPS:
            raise ParameterError(
                f"integration needed more than {MAX_STEPS} steps by t = {tc!r} s of "
                f"[{t[0]!r}, {t_end!r}] s: the dynamics are too fast for this horizon "
                f"(time constant about {m / model._max_slope:.3g} s). Shorten t or check "
                "the mass"
            )
        while stops[stop] <= tc:
            stop += 1
        t_stop = float(stops[stop])
        if tc + h * (1.0 + 1e-9) >= t_stop - 1e-15 * abs(t_stop):  # as per scenario
            h, t_new = t_stop - tc, t_stop
        else:
            t_new = tc + h
        ks, u_new, err = _dp_step(rhs, tc, u, h, k1)
        scale = atol + rtol * np.maximum(np.abs(u), np.abs(u_new))
        ratio = float(np.max(err / scale))
        cut = float(np.min(_kink_fraction(model._kink_speeds, u, u_new)))
        if ratio <= 1.0 and cut >= 1.0:
            jj = int(np.searchsorted(t, t_new, side="right"))
            if t_new >= t_end:
                jj = nt
            if jj > j:
                x = (t[j:jj] - tc) / h
                powers = np.stack([x, x**2, x**3, x**4])  # (4, p)
                q = np.tensordot(_P, np.stack(ks), axes=(0, 0))  # (4, k, n)
                out[..., j:jj] = u[..., None] + h * np.tensordot(q, powers, axes=(0, 0))
                out[..., jj - 1] = u_new if t[jj - 1] == t_new else out[..., jj - 1]
                err_out[..., j:jj] = (acc + err)[..., None]
                j = jj
            acc += err
            gone = ((u_new < lo - tol) | (u_new > hi + tol)) & np.isinf(exit_t)
            if np.any(gone):
                exit_t[gone] = _crossing_time(tc, h, u[gone], u_new[gone], lo, hi)
                exit_u[gone] = u_new[gone]
            u, k1, tc = u_new, ks[6], t_new
            factor = 5.0 if ratio == 0 else min(5.0, 0.9 * ratio**-0.2)
        elif ratio > 1.0:
            factor = max(0.2, 0.9 * ratio**-0.2)
            if cut < 1.0:
                factor = min(factor, cut * 1.001)
        else:  # retry to end just past the kink
            factor = cut * 1.001
        h *= factor
    return out, err_out, (exit_t, exit_u)


def nominal_only(model, thrust=None, t=None, u0=None, *, rpm=None) -> np.ndarray:
    """The nominal speed [m/s] alone, without bounds, checks or reference.

    For inner loops (tuning, optimisation) where only the nominal is wanted; it uses
    the same integrator as :func:`simulate`.
    """
    t = _check_times(t)
    u0 = model._check_speed(u0, "u0")
    n = None if u0.ndim == 0 else len(u0)
    forcing = _shaft_forcing(model, rpm, t, n) if rpm is not None else _thrust_forcing(
        thrust, t, n)
    speeds, _, _ = _integrate(model, forcing, t, np.atleast_1d(u0).astype(float)[None, :], [0])
    return speeds[0, 0] if n is None else speeds[0]
