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

Integration uses fixed steps of the Dormand-Prince 5(4) pair: every output interval is
split so that ``h * a_max / m <= 0.1``. The embedded error estimate of each step is
accumulated into ``result.numerical_margin`` and the bounds are widened outward by it,
so integration error cannot eat into the enclosure.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import integrate

from .errors import DomainError, DomainWarning, ParameterError, check_finite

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
_E = tuple(b5 - b4 for b5, b4 in zip(_B5, _B4))

#: Which blended resistance drives each trajectory (see fuzzyship.model.LINES).
_TRAJECTORIES = (("nominal", 0), ("lower", 1), ("upper", 2))


@dataclass(frozen=True)
class DomainExit:
    """A trajectory left the speed range where its lines bound R(u)."""

    scenario: int  # index into u0 (0 for a scalar run)
    trajectory: str  # 'lower', 'upper', 'nominal' or 'reference'
    time: float  # first output time outside the range [s]
    speed: float  # speed there [m/s]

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
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0))
        raise ParameterError(
            f"t must be strictly increasing, but t[{k + 1}] = {t[k + 1]!r} follows "
            f"t[{k}] = {t[k]!r}"
        )
    return t


def _thrust_callable(thrust, t: np.ndarray, n: int | None) -> Callable:
    """Turn a constant, a sampled programme or a callable into ``f(t, u) -> T``.

    Samples over ``t`` are joined linearly in time.
    """
    if callable(thrust):
        return thrust
    if thrust is None:
        raise ParameterError("give thrust [N] (constant, array over t or callable f(t, u))")
    arr = check_finite("thrust", thrust)
    nt = len(t)
    if arr.ndim == 0:
        value = float(arr)
        return lambda tt, u: value
    if n is None:
        if arr.shape == (nt,):
            return lambda tt, u: np.interp(tt, t, arr)
        raise ParameterError(
            f"thrust for a scalar u0 must be a number or have shape ({nt},) like t, "
            f"got shape {arr.shape}"
        )
    if arr.shape == (n,):
        return lambda tt, u: arr
    if arr.ndim == 2 and arr.shape[1] == nt and arr.shape[0] in (1, n):
        def sampled(tt, u):
            k = int(np.clip(np.searchsorted(t, tt, side="right") - 1, 0, nt - 2))
            lam = (tt - t[k]) / (t[k + 1] - t[k])
            return (1 - lam) * arr[:, k] + lam * arr[:, k + 1]

        return sampled
    raise ParameterError(
        f"thrust for u0 of shape ({n},) must be a number, shape ({n},) or ({n}, {nt}) "
        f"(or (1, {nt}) for one programme shared by all), got shape {arr.shape}"
    )


def _shaft_thrust(model, rpm, t):
    if model.propeller is None:
        raise ParameterError(f"model {model.name!r} has no propeller, so it cannot take rpm")
    if callable(rpm):
        def n_of_t(tt):
            return np.asarray(rpm(tt), dtype=float) / 60.0
    else:
        arr = check_finite("rpm", rpm)
        if arr.ndim == 0:
            n_const = float(arr) / 60.0

            def n_of_t(tt):
                return n_const
        elif arr.shape[-1] == len(t):
            def n_of_t(tt):
                k = int(np.clip(np.searchsorted(t, tt, side="right") - 1, 0, len(t) - 2))
                lam = (tt - t[k]) / (t[k + 1] - t[k])
                return ((1 - lam) * arr[..., k] + lam * arr[..., k + 1]) / 60.0
        else:
            raise ParameterError(
                f"rpm must be a number, an array over t (last axis {len(t)}) or a callable, "
                f"got shape {arr.shape}"
            )
    prop = model.propeller

    def thrust(tt, u):
        return prop.net_thrust(u, n_of_t(tt))

    return thrust


def _evaluate_thrust(f, tt, u, shape):
    try:
        value = f(tt, u)
    except (DomainError, ParameterError):
        raise
    value = np.asarray(value, dtype=float)
    try:
        value = np.broadcast_to(value, shape)
    except ValueError:
        raise ParameterError(
            f"thrust callable returned shape {value.shape} at t = {tt!r} s; expected a number "
            f"or shape {shape} like u"
        ) from None
    if not np.all(np.isfinite(value)):
        raise ParameterError(
            f"thrust callable returned a non-finite value at t = {tt!r} s: {value.ravel()[:3]!r}"
        )
    return value


# -- integration ----------------------------------------------------------------


def _max_rate(model) -> float:
    return max(r.slope for r in model.rules) / model.total_mass


def _substeps(model, dt: float) -> int:
    return max(1, math.ceil(dt * _max_rate(model) / STEP_RATE))


def rk4_step(model, u, thrust, dt: float, line_index: int):
    """One side-effect-free step of ``m du/dt = T - R_line(u)`` by classical RK4.

    ``thrust`` [N] is held constant over the step. Scalar inputs take a pure-Python
    path; arrays are vectorised (broadcast).
    """
    m = model.total_mass
    ns = _substeps(model, dt)
    h = dt / ns
    if np.ndim(u) == 0 and np.ndim(thrust) == 0:
        uu, T = float(u), float(thrust)
        model._scalar_derivative(uu, T, line_index)  # validates u and thrust
        res = model._scalar_resistance
        for _ in range(ns):
            k1 = (T - res(uu, line_index)) / m
            k2 = (T - res(uu + 0.5 * h * k1, line_index)) / m
            k3 = (T - res(uu + 0.5 * h * k2, line_index)) / m
            k4 = (T - res(uu + h * k3, line_index)) / m
            uu = uu + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        return uu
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


def _reference(model, f, t, u0, scalar):
    """Exact non-linear speeds by solve_ivp (DOP853, rtol 1e-11), one scenario at a time."""
    curve = model.curve
    m = model.total_mass
    lo, hi = curve.domain
    out = np.empty((len(u0), len(t)))
    scale = max(1.0, *(abs(x) for x in model.speed_range))
    for i, ui in enumerate(u0):
        def rhs(tt, y, i=i):
            uu = y[0] if scalar else np.full(len(u0), y[0])
            thrust = _evaluate_thrust(f, tt, uu, np.shape(uu))
            thrust = float(thrust) if scalar else float(thrust[i])
            return [(thrust - float(curve(y[0]))) / m]

        def leave(tt, y):
            return min(y[0] - lo, hi - y[0])

        leave.terminal = True
        sol = integrate.solve_ivp(
            rhs, (t[0], t[-1]), [ui], method="DOP853", t_eval=t,
            rtol=1e-11, atol=1e-13 * scale,
            events=leave if (math.isfinite(lo) or math.isfinite(hi)) else None,
        )
        if sol.status != 0 or sol.y.shape[1] != len(t):
            raise DomainError(
                f"the exact reference of scenario {i} left the resistance curve's domain "
                f"[{lo!r}, {hi!r}] m/s (or failed: {sol.message}); shorten t or lower thrust"
            )
        out[i] = sol.y[0]
    return out


def _find_exits(t, arrays: dict, speed_range) -> list[DomainExit]:
    lo, hi = speed_range
    tol = 1e-12 * max(1.0, abs(lo), abs(hi))
    exits = []
    for name, arr in arrays.items():
        outside = (arr < lo - tol) | (arr > hi + tol)
        for i in np.flatnonzero(outside.any(axis=1)):
            k = int(np.argmax(outside[i]))
            exits.append(DomainExit(int(i), name, float(t[k]), float(arr[i, k])))
    return exits


def simulate(
    model,
    thrust=None,
    t=None,
    u0=None,
    *,
    rpm=None,
    reference: bool = False,
    on_exit: str = "warn",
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
        f = _shaft_thrust(model, rpm, t)
    else:
        f = _thrust_callable(thrust, t, n)
    u_start = np.atleast_1d(u0).astype(float)

    # scalar runs hand the callable plain numbers, batch runs arrays of shape (n,)
    def f_shaped(tt, u):
        return f(tt, u[0] if scalar else u)

    u3 = np.stack([u_start] * 3)
    lines = [line for _, line in _TRAJECTORIES]
    speeds, errs = _dp45_run(model, f_shaped, t, u3, lines)
    nominal, lower, upper = speeds
    margin = np.maximum(errs[1], errs[2])
    lower = lower - margin
    upper = upper + margin
    ref = _reference(model, f, t, u_start, scalar) if reference else None
    arrays = {"lower": lower, "upper": upper, "nominal": nominal}
    exits = _find_exits(t, arrays, model.speed_range)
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


def _dp45_run(model, f, t, u0, lines):
    """Integrate ``m du/dt = f(t, u) - R_line(u)`` for each row of ``u0``.

    ``u0`` has shape ``(k, n)``, row ``i`` driven by line family ``lines[i]``; the
    thrust callable sees one row (shape ``(n,)``) at a time. Returns the speeds and the
    accumulated embedded error estimates, both of shape ``(k, n, len(t))``.
    """
    m = model.total_mass
    k, n = u0.shape
    out = np.empty((k, n, len(t)))
    err = np.zeros((k, n, len(t)))
    out[..., 0] = u0
    u = u0.copy()
    acc = np.zeros_like(u)
    rate = _max_rate(model)
    blend = model._blend

    def rhs(tt, uu):
        du = np.empty_like(uu)
        for i, line in enumerate(lines):
            thrust = _evaluate_thrust(f, tt, uu[i], (n,))
            du[i] = (thrust - blend(uu[i], line)) / m
        return du

    k1 = rhs(t[0], u)
    for j in range(len(t) - 1):
        dt = t[j + 1] - t[j]
        ns = max(1, math.ceil(dt * rate / STEP_RATE))
        h = dt / ns
        for s in range(ns):
            t0 = t[j] + s * h
            ks = [k1]
            for stage in range(1, 7):
                ui = u
                for a, kk in zip(_A[stage], ks):
                    if a:
                        ui = ui + (h * a) * kk
                ks.append(rhs(t0 + _C[stage] * h, ui))
            # the last stage is evaluated at the new solution (FSAL): reuse it
            u = ui
            k1 = ks[6]
            acc = acc + np.abs(h * sum(e * kk for e, kk in zip(_E, ks) if e))
        out[..., j + 1] = u
        err[..., j + 1] = acc
    return out, err


def nominal_only(model, thrust=None, t=None, u0=None, *, rpm=None) -> np.ndarray:
    """The nominal speed [m/s] alone, without bounds, checks or reference.

    For inner loops (tuning, optimisation) where only the nominal is wanted; it uses
    the same integrator as :func:`simulate`, so the two agree exactly.
    """
    t = _check_times(t)
    u0 = model._check_speed(u0, "u0")
    scalar = u0.ndim == 0
    f = _shaft_thrust(model, rpm, t) if rpm is not None else _thrust_callable(
        thrust, t, None if scalar else len(u0))

    def f_shaped(tt, u):
        return f(tt, u[0] if scalar else u)

    speeds, _ = _dp45_run(model, f_shaped, t, np.atleast_1d(u0).astype(float)[None, :], [0])
    return speeds[0, 0] if scalar else speeds[0]
