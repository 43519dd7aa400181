"""Trajectories of the surge model with their guaranteed bounds.

:func:`simulate` integrates three speeds at once, vectorised over scenarios:

* ``nominal``: ``m du/dt = T - R_nom(u)``, the Takagi-Sugeno blend of the rules' nominal
  lines (each through R at its rule's node, ``docs/ts_model.md``);
* ``lower``: ``m du/dt = T - R_hi(u)``, more resistance, so a lower speed;
* ``upper``: ``m du/dt = T - R_lo(u)``, less resistance, so a higher speed.

By the comparison principle ``lower <= u_true <= upper`` while both bounds stay inside
the model's speed range, where ``R_lo <= R <= R_hi``; this holds for thrust that
depends on speed too (a propeller, a speed controller), since all three see the same
``T(t, u)`` at equal speed. A trajectory that leaves the range is held at the end it
crossed while its force points outward (the saturated dynamics; nothing is
extrapolated), and reported in ``result.exits`` and by a
:class:`~fuzzyship.errors.DomainWarning` (silently with ``on_exit="clip"``, or a
:class:`~fuzzyship.errors.DomainError` with ``on_exit="raise"``).

The integration is :mod:`fuzzyship.engine`'s compiled adaptive Dormand-Prince 5(4)
(:data:`RTOL`, or ``rtol=``), one clock per trajectory; the thrust is turned into what
the engine needs by :mod:`fuzzyship.programme`. Both bounds are widened outward by a
numerical margin, ``result.numerical_margin``. For a thrust or shaft-speed programme and
for ``SpeedFeedback`` it is *proved* (``docs/margin.md``) and ``result.rigorous`` is True;
for user callables it is the accumulated error estimate times
:data:`MARGIN_SAFETY`, checked against tight ``solve_ivp`` references in the tests and in
``benchmarks/stress.py`` but not proved, and ``result.rigour`` says so
(``docs/engine.md`` §4).
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import warnings
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy import integrate

from . import blend, engine
from .api import callable_module
from .blend import TRAJECTORIES
from .errors import (
    DomainError,
    DomainExit,
    DomainWarning,
    FuzzyshipError,
    LawValueError,
    ParameterError,
    PerformanceWarning,
    ReferenceFailure,
    brief_repr,
    check_finite,
    check_increasing,
    check_real,
    exits_message,
)
from .programme import (
    Drive,
    as_drive,
    check_callable_shaft_speed,
    check_stateless,
    evaluate,
    shaft_speed_argument,
)
from .uncertainty import Uncertainty, current_interval_reason, line_rows

__all__ = ["simulate", "SimulationResult", "TrajectoriesNotKept", "DomainExit", "Lines",
           "reference_speed", "nominal_only", "run_lines", "step_line", "checked_force",
           "raised_error",
           "STEP_RATE", "RTOL", "ATOL", "MARGIN_SAFETY", "MAX_STEPS", "OUTPUTS", "check_times"]

# the integrator's settings live with it, in fuzzyship.engine
STEP_RATE, RTOL, ATOL = engine.STEP_RATE, engine.RTOL, engine.ATOL
MARGIN_SAFETY, MAX_STEPS = engine.MARGIN_SAFETY, engine.MAX_STEPS

#: What :func:`simulate` keeps: every output, the summary per scenario, or the final value.
OUTPUTS = {"all": engine.OUT_ALL, "summary": engine.OUT_SUMMARY, "final": engine.OUT_FINAL}


class Lines(NamedTuple):
    """One value per line: the nominal speed and its guaranteed bounds [m/s]."""

    nominal: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


class TrajectoriesNotKept(ParameterError, AttributeError):
    """A trajectory of a :class:`SimulationResult` that ``outputs="final"`` or
    ``"summary"`` did not keep; an AttributeError too, so that ``hasattr`` and
    ``getattr(result, "nominal", None)`` answer instead of raising."""


class _Trajectory:
    """A trajectory field of :class:`SimulationResult`: where ``outputs`` kept none, its
    access raises :class:`TrajectoriesNotKept`, naming what was kept, instead of handing
    back None."""

    def __set_name__(self, owner, name):
        self.name, self.slot = name, "_" + name

    def __get__(self, obj, owner=None):
        if obj is None:  # the dataclass asks for a default: there is none
            raise AttributeError(self.name)
        value = _stored(obj, self.name)
        if value is None:
            obj.require_trajectories(self.name)
        return value

    def __set__(self, obj, value):
        obj.__dict__[self.slot] = value


def _stored(result, name):
    """The trajectory ``name`` as stored: under ``_name``, or under ``name`` in a result
    pickled before the trajectories became :class:`_Trajectory` fields."""
    stored = result.__dict__
    return stored[f"_{name}"] if f"_{name}" in stored else stored.get(name)


@dataclass(frozen=True, eq=False, repr=False)
class SimulationResult:
    """Speeds [m/s] over time [s] with guaranteed bounds.

    Arrays have shape ``(len(t),)`` for a scalar ``u0`` and ``(n, len(t))`` for
    ``u0`` of shape ``(n,)``. With ``outputs="final"`` or ``"summary"`` no trajectory
    is kept: :attr:`nominal`, :attr:`lower` and :attr:`upper` raise a
    :class:`TrajectoriesNotKept` (a :class:`~fuzzyship.errors.ParameterError` and an
    AttributeError) that says so, :attr:`has_trajectories` is False, and :attr:`final`
    (with :attr:`minimum`, :attr:`maximum`) holds one value per scenario;
    ``dataclasses.replace`` and ``asdict`` then need ``outputs="all"``.

    Attributes
    ----------
    t : ndarray
        Output times [s].
    nominal, lower, upper : ndarray
        Nominal TS speed and its guaranteed bounds [m/s] (widened by
        :attr:`numerical_margin`).
    band : ndarray
        A-priori band ``g/s (1 - exp(-s (t - t0)/m))`` [m/s] over ``t``, known before
        simulating (valid for thrust that does not grow with speed). It is the model's
        alone, so it is NaN under interval parameters (``uncertainty``), which widen the
        bounds beyond it; :meth:`SurgeModel.band_above` gives a steady band that
        includes them.
    reference : ndarray or None
        Exact non-linear speed [m/s] from ``solve_ivp`` (``reference=True``), at every
        output time whatever ``outputs`` is (it is solved at them all).
    exits : tuple of DomainExit
        Every trajectory that left the speed range; empty when all bounds hold.
    numerical_margin : ndarray
        Numerical margin [m/s] by which both bounds were widened: proved for a thrust
        programme (``docs/margin.md``), else the accumulated integration-error estimate
        (the larger of the two bounds' own). For ``outputs="final"`` and ``"summary"``
        one value per scenario: the largest over the run, by which :attr:`final`,
        :attr:`minimum` and :attr:`maximum` are widened.
    model : SurgeModel
        The model simulated.
    outputs : str
        ``"all"``, ``"summary"`` or ``"final"``: what was kept.
    final : Lines
        Speeds [m/s] at ``t[-1]``: nominal and the (widened) bounds.
    minimum, maximum : Lines or None
        Smallest and largest value [m/s] of each line over the output times and the
        integration's step ends (None for ``outputs="final"``).
    steps : ndarray of int
        Integration steps taken, per line and scenario, shape ``(3, n)`` (``(3,)``).
    uncertainty : Uncertainty or None
        The interval parameters the bounds cover, with a known ``disturbance`` or
        ``current`` of the call added to them (:meth:`Uncertainty.shifted`).
    shifts : ndarray or None
        Current shift [m/s] of each line, shape ``(rows, 3)``: line ``k`` bounds R on
        the speed range shifted by ``shifts[:, k]`` (rows: the scenarios' parameter
        rows); None is no shift.
    rigorous : bool
        True when every input is of a kind whose numerical margin is *proved*
        (``docs/margin.md``): then, while :attr:`ok`, ``lower <= u_true <= upper`` is a
        theorem about the model's lines, not a measured property. False otherwise, with
        the reason in :attr:`rigour`; the bounds are then still widened by the
        error-estimate margin, which the tests check but nothing proves.
    rigour : str
        Why :attr:`rigorous` is False (empty when it is True).
    """

    t: np.ndarray
    nominal: np.ndarray = _Trajectory()
    lower: np.ndarray = _Trajectory()
    upper: np.ndarray = _Trajectory()
    band: np.ndarray
    reference: np.ndarray | None
    exits: tuple[DomainExit, ...]
    numerical_margin: np.ndarray
    model: object
    outputs: str = "all"
    final: Lines | None = None
    minimum: Lines | None = None
    maximum: Lines | None = None
    steps: np.ndarray | None = None
    uncertainty: Uncertainty | None = None
    # (rows, 3) current shift of each line: line k bounds R on [lo, hi] + shifts[:, k]
    shifts: np.ndarray | None = None
    rigorous: bool = False
    rigour: str = "not assessed"

    def require_trajectories(self, what: str) -> None:
        """Raise a :class:`~fuzzyship.errors.ParameterError` naming ``what`` when the
        result has no trajectories (``outputs='summary'`` or ``'final'``)."""
        if not self.has_trajectories:
            raise TrajectoriesNotKept(
                f"{what} needs the trajectories: run simulate(..., outputs='all'), not "
                f"outputs={self.outputs!r} (which keeps .final"
                + (", .minimum and .maximum)" if self.outputs == "summary" else ")")
            )

    @property
    def has_trajectories(self) -> bool:
        """False with ``outputs="final"`` or ``"summary"``: no speeds over :attr:`t`."""
        return _stored(self, "nominal") is not None

    def __repr__(self):
        # one value per scenario in final; a hand-built result may have trajectories only,
        # or neither
        stored = _stored(self, "nominal")
        per_scenario = (self.final.nominal if self.final is not None
                        else None if stored is None or np.size(stored) == 0
                        else np.asarray(stored)[..., -1])
        n = "?" if per_scenario is None else int(np.size(per_scenario))
        t = np.ravel(np.asarray(self.t, dtype=float))
        span = f" over [{t[0]:g}, {t[-1]:g}] s" if t.size else ""
        return (f"SimulationResult(outputs={self.outputs!r}, scenarios={n}, times={t.size}"
                f"{span}, ok={self.ok}, "
                f"rigorous={self.rigorous}, exits={len(self.exits)})")

    @property
    def ok(self) -> bool:
        """True when no bound left the speed range. Then the bounds enclose the exact
        speed, with a proved numerical margin where :attr:`rigorous` is True, and with
        the integrator's error estimate where it is not (a user's callable:
        :attr:`rigour` says why)."""
        return not any(e.trajectory in ("lower", "upper") for e in self.exits)

    @property
    def valid(self) -> np.ndarray:
        """Boolean mask, same shape as :attr:`nominal`: True where both bounds hold."""
        self.require_trajectories("valid")
        lo, hi = self.model.speed_range
        shifts = np.zeros((1, 3)) if self.shifts is None else self.shifts
        s_low, s_high = (shifts[:, k] if np.ndim(self.lower) == 1 and shifts.shape[0] == 1
                         else shifts[:, k, None] for k in (1, 2))
        if np.ndim(self.lower) == 1:
            s_low, s_high = float(s_low[0]), float(s_high[0])
        inside = ((self.lower >= lo + s_low) & (self.lower <= hi + s_low)
                  & (self.upper >= lo + s_high) & (self.upper <= hi + s_high))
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
        self.require_trajectories("width")
        return self.upper - self.lower

    @property
    def nominal_error(self) -> np.ndarray:
        """``nominal - reference`` [m/s]; needs ``reference=True``."""
        if self.reference is None:
            raise ParameterError("run simulate(..., reference=True) to get nominal_error")
        return self.nominal - self.reference

    def regime_time(self) -> dict[str, float]:
        """Seconds the nominal speed spends in each regime (largest weight) [s]; for a
        batch, the mean over its scenarios."""
        self.require_trajectories("regime_time")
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
        """Plot the trajectories with their bands; see :func:`fuzzyship.plot.plot_simulation`.

        Parameters
        ----------
        ax : None, Axes or pair of Axes
            Where to draw, as in :func:`fuzzyship.plot.plot_simulation`.
        **kwargs
            Passed to :func:`fuzzyship.plot.plot_simulation`.
        """
        from .plot import plot_simulation

        return plot_simulation(self, ax=ax, **kwargs)




# -- inputs ---------------------------------------------------------------------


def _real(name: str, value):
    """Refuse complex input (numpy would drop the imaginary part with a warning)."""
    try:
        complex_ = isinstance(value, complex) or np.iscomplexobj(value)
    except ValueError:  # ragged: one sequence per scenario
        complex_ = any(np.iscomplexobj(part) for part in value)
    if complex_:
        raise ParameterError(
            f"{name} must be real, got a complex value ({np.ravel(np.asarray(value))[:3]!r}); "
            "pass the real part explicitly if that is what you mean"
        )
    return value


def check_times(t) -> np.ndarray:
    """Output times ``t`` [s] checked: real, finite, 1-D, at least 2, increasing.

    Parameters
    ----------
    t : array_like
        Output times [s].

    Returns
    -------
    ndarray
        ``t`` as floats.

    Raises
    ------
    ParameterError
        Naming what is wrong.
    """
    if t is None:
        raise ParameterError("t is required: an increasing array of output times [s]")
    t = check_finite("t", _real("t", t))
    if t.ndim != 1 or len(t) < 2:
        raise ParameterError(f"t must be a 1-D array of at least 2 times [s], got shape {t.shape}")
    check_increasing("t", t)
    return t


def _check_rtol(rtol):
    if rtol is None:
        return RTOL
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float)) or not 1e-13 <= rtol <= 1e-3:
        raise ParameterError(f"rtol must be a number in [1e-13, 1e-3], got {rtol!r}")
    return float(rtol)


#: Real-axis stability limit of explicit Dormand-Prince 5(4): ``h * |lambda| <= 3.3``.
_STABILITY = 3.3


def _check_stiffness(model, t) -> None:
    """Refuse up front a horizon the explicit integrator cannot cover in MAX_STEPS.

    Near the fastest rule the step is capped by stability at ``3.3 m / a_max``, so
    ``horizon * a_max / (3.3 m)`` steps estimate the cost. Without this check a stiff
    model (a tiny mass) would grind through MAX_STEPS steps before refusing.
    """
    m = model.total_mass
    a_max = model.table.max_slope
    horizon = float(t[-1] - t[0])
    estimate = horizon * a_max / (_STABILITY * m)
    if estimate > MAX_STEPS:
        raise ParameterError(
            f"integration would need more than {MAX_STEPS} steps (about {estimate:.3g}) over "
            f"[{float(t[0])!r}, {float(t[-1])!r}] s: the dynamics are too fast for this "
            f"horizon (time constant about {m / a_max:.3g} s: mass {m:.6g} kg over the "
            f"steepest rule slope {a_max:.6g} N s/m). Shorten t to at most "
            f"{_STABILITY * MAX_STEPS * m / a_max:.3g} s, or check the mass and the "
            "resistance curve"
        )


# -- Python callables -------------------------------------------------------------


def _first(x) -> float:
    return float(np.ravel(x)[0])


def raised_error(exc, label: str, name: str, t, u=None) -> ParameterError:
    """The error for a user's callable ``name`` (what the user gave: ``label``) that
    raised ``exc`` at time ``t`` [s] (and speed ``u`` [m/s]; first entries)."""
    at = f"t = {_first(t)!r} s" + ("" if u is None else f", u = {_first(u)!r} m/s")
    if isinstance(exc, LawValueError):  # our own check around the user's code: it
        # names the time already
        return LawValueError(f"{label} {name} (at u = {_first(u)!r} m/s): {exc}"
                             if u is not None else f"{label} {name}: {exc}")
    return ParameterError(f"{label} {name} raised {type(exc).__name__}: {exc} at {at}")


_FLOAT = np.dtype(np.float64)


def checked_force(value, t, shape, label: str, name: str) -> np.ndarray:
    """A Python callable's returned force [N] as a float array of ``shape``, or a
    ParameterError naming ``label`` and the callable ``name`` and the time ``t`` [s]
    (its first entry) for None, a non-number (:func:`~fuzzyship.errors.check_real`), a
    wrong shape or a non-finite value."""
    if type(value) is np.ndarray and value.dtype is _FLOAT and value.shape == shape:
        # the common case, a float array of the right shape, in one reduction: the
        # sum is finite only without NaN or inf (else the checks below say which)
        if math.isfinite(value.sum()):
            return value
    if value is None:  # numpy would read it as NaN
        raise ParameterError(
            f"{label} returned None at t = {_first(t)!r} s, not a number [N] ({name}); "
            "does it end with a return?"
        )
    try:
        arr = check_real("its value", value)
    except ParameterError as exc:
        raise ParameterError(
            f"{label} returned {brief_repr(value)} at t = {_first(t)!r} s, not a number [N] "
            f"({name}): {exc}"
        ) from None
    if arr.shape != shape:
        try:
            # one number for a scalar run may come as a 1-element array
            arr = arr.reshape(()) if shape == () and arr.size == 1 else np.broadcast_to(
                arr, shape)
        except ValueError:
            raise ParameterError(
                f"{label} returned shape {arr.shape} at t = {_first(t)!r} s; expected a "
                f"number or shape {shape} like u ({name})"
            ) from None
    # a finite sum has no NaN or inf in it: one reduction instead of a mask and another
    if not math.isfinite(arr.sum()) and not np.all(np.isfinite(arr)):
        raise ParameterError(
            f"{label} returned a non-finite value at t = {_first(t)!r} s: "
            f"{arr.ravel()[:3].tolist()!r} [N] ({name})"
        )
    return arr


def _python_force(drive: Drive, k: int, n: int):
    """``force(t, u, members)`` for :func:`fuzzyship.engine.integrate_lockstep`.

    Batch runs call the user's ``f(t, u)`` once per stage and line with ``t`` and ``u``
    arrays of shape ``(n,)``, one time per scenario since each trajectory keeps its own
    clock; scalar runs call it with floats. A callable that only takes a scalar time
    is then called per trajectory, with a :class:`PerformanceWarning`.
    """
    f = drive.python
    label, name = drive.label, drive.name
    state = {"per_trajectory": drive.scalar}

    def fail(exc, tt, uu):
        return raised_error(exc, label, name, tt, uu)

    def checked(value, tt, shape):
        return checked_force(value, tt, shape, label, name)

    def one_by_one(tt, uu, members):
        out = np.zeros(tt.size)
        for e in members:
            te, ue = float(tt[e]), float(uu[e])
            try:
                value = f(te, ue)
            except Exception as exc:  # the user's code: say which callable and when
                raise fail(exc, te, ue) from exc
            if type(value) is float and math.isfinite(value):  # the common case, cheaply
                out[e] = value
            else:
                out[e] = float(checked(value, te, ()))
        return out

    def force(tt, uu, members):
        if state["per_trajectory"]:
            return one_by_one(tt, uu, members)
        T, U = tt.reshape(k, n), uu.reshape(k, n)
        out = np.empty((k, n))
        for line in range(k):
            try:
                value = f(T[line], U[line])
            except FuzzyshipError as exc:  # a deliberate refusal, not a scalar-only law
                raise fail(exc, T[line], U[line]) from exc
            except (TypeError, ValueError):
                # e.g. ``1e5 if t < 50 else 0``: it needs one time at a time
                warnings.warn(
                    f"{label} {name} fails on arrays of times and speeds; calling it once "
                    "per trajectory and stage instead, which is slow. Write it with numpy "
                    "(np.where instead of if), or as a numba.njit function f(t, u) for "
                    "the compiled path",
                    PerformanceWarning, stacklevel=6,
                )
                state["per_trajectory"] = True
                return one_by_one(tt, uu, members)
            except Exception as exc:
                raise fail(exc, T[line], U[line]) from exc
            out[line] = checked(value, T[line], (n,))
        return out.reshape(-1)

    return force


# -- running the engine --------------------------------------------------------------


def run_lines(model, drive: Drive, t, u0, lines=(0, 1, 2), *, rtol=RTOL, mode=engine.OUT_ALL,
              rows=None, hold=False, max_step=None, stop_at_exit=False):
    """Integrate the given lines for every scenario: the one entry to the engine.

    Parameters
    ----------
    model : SurgeModel, or a plant of the same attributes
        What the engine needs of it: ``table`` (a :class:`~fuzzyship.blend.BlendTable`),
        ``total_mass`` [kg] (for the refusal of a too stiff horizon and messages),
        ``atol`` [m/s] and ``first_step`` [s], and, when ``rows`` is not given,
        ``propeller`` and ``uncertainty``. :mod:`fuzzyship.bounds` passes the one-line
        plants of the paper's bounding solutions (:meth:`BlendTable.line
        <fuzzyship.blend.BlendTable.line>`).
    drive : Drive
        From :func:`fuzzyship.programme.as_drive`.
    t : ndarray
        Output times [s].
    u0 : ndarray, shape (n,)
        Initial speeds [m/s].
    lines : sequence of int
        Line indices (:data:`fuzzyship.blend.LINE_NAMES`). For ``OUT_ALL`` the lower
        line's outputs are widened down and the upper line's up, both by the larger of
        their numerical margins; the per-trajectory values in ``res`` are unwidened.
    rtol : float
    mode : int
        ``engine.OUT_ALL``, ``OUT_SUMMARY`` or ``OUT_FINAL``.
    rows : ndarray, optional
        The lines' parameter rows, :func:`fuzzyship.uncertainty.line_rows` (default: the
        model's own, :attr:`SurgeModel.uncertainty` included).
    hold : bool
        Hold a trajectory that leaves its range at the end it crossed while its rate there
        points outward, releasing it when the rate turns inward (``docs/engine.md`` §5);
        False (the default here) lets it carry on along the blend's extension. Either way
        the first exit is in ``res``.
    max_step : float, optional
        Longest integration step [s] (default: no limit). Steps also end at every time in
        ``drive.stops`` (programme corners and declared breakpoints).
    stop_at_exit : bool
        End each trajectory where it first leaves the range (with ``hold``; a Python
        callable's drive only): its later outputs are NaN
        (:func:`fuzzyship.engine.integrate_lockstep`).

    Returns
    -------
    speeds : ndarray
        ``(len(lines), n, len(t))`` for ``OUT_ALL``, else None.
    margin : ndarray
        ``(n, len(t))`` larger margin of the bounds for ``OUT_ALL``, else None.
    res : ndarray
        ``(len(lines), n, len(engine.RESULT_FIELDS))`` per-trajectory summary.
    """
    # one Python frame between the callers and the engine: a second one (a wrapper
    # taking a table) made numba's first compile 1-2 s slower, measured and not
    # understood (README, "Cold compile")
    table = model.table
    _check_stiffness(model, t)
    horizon = float(t[-1] - t[0])
    if max_step is not None and horizon / max_step > MAX_STEPS:
        raise ParameterError(
            f"max_step = {max_step!r} s would need more than {MAX_STEPS} steps over "
            f"[{float(t[0])!r}, {float(t[-1])!r}] s; give a max_step of at least "
            f"{horizon / MAX_STEPS:.3g} s or a shorter horizon"
        )
    if stop_at_exit and not (hold and drive.python is not None):
        raise ParameterError("stop_at_exit needs hold=True and a Python callable's drive")
    if rows is None:
        rows = line_rows(model, model.uncertainty)
    rows = np.array(rows, dtype=float, order="C")
    if drive.kind == engine.FORCE_FEEDBACK and drive.params.size > engine.FEEDBACK_PARAMS:
        # PropellerLimits: they must not cross at a speed the law sees, the range
        # shifted by the current of each line run
        shifts = rows[:, np.asarray(lines, dtype=np.int64), engine.U_SHIFT]
        lo, hi = model.speed_range
        drive.law.thrust_limits.check_apart(lo + float(shifts.min()),
                                            hi + float(shifts.max()))
    if rows.shape[0] not in (1, u0.size):
        raise ParameterError(
            f"uncertainty intervals are given for {rows.shape[0]} scenarios, but u0 has "
            f"{u0.size}"
        )
    lines = np.asarray(lines, dtype=np.int64)
    widens = np.array([blend.WIDENING[int(k)] for k in lines])
    ops = np.zeros(lines.size, dtype=np.int64)
    first = True
    for i, k in enumerate(lines):
        if k != 0:
            ops[i] = 1 if first else 2
            first = False
    n, nt, k = u0.size, t.size, lines.size
    # fresh writable copies: a read-only array would be another signature to compile
    t = np.array(t, dtype=float)
    u0 = np.array(u0, dtype=float)
    h0 = min(model.first_step, float(t[-1] - t[0]))
    atol = model.atol
    hold = np.int64(1 if hold else 0)
    max_step = math.inf if max_step is None else float(max_step)
    if mode == engine.OUT_ALL:
        out = np.empty((k, n, nt))
        margin = np.zeros((n, nt))
    else:
        out, margin = np.empty((1, 1, 1)), np.empty((1, 1))
    if drive.python is None:
        res = np.empty((k, n, len(engine.RESULT_FIELDS)))
        if n:
            # a few scenarios on one thread: the parallel kernel compiles when needed
            kernel = (engine.integrate_batch if n >= engine.PARALLEL_BATCH_MIN
                      else engine.integrate_serial)
            kernel(
                table.data, table.index, rows, lines, widens, ops,
                drive.kind, drive.times, drive.values, drive.params, drive.user, drive.stops, t,
                u0, h0, max_step, rtol, atol, MAX_STEPS, mode, MARGIN_SAFETY, hold,
                engine.line_slope_bounds(table), out, margin, res)
    else:
        res = np.empty((k * n, len(engine.RESULT_FIELDS)))
        if n:
            engine.integrate_lockstep(
                table.data, table.index, rows, lines, widens, ops,
                _python_force(drive, k, n), drive.stops, t, u0, h0, rtol, atol, MAX_STEPS,
                mode, MARGIN_SAFETY, out, margin, res, hold=hold, max_step=max_step,
                stop_at_exit=stop_at_exit)
        res = res.reshape(k, n, len(engine.RESULT_FIELDS))
    _raise_on_status(model, res, drive, lines, rows)
    if mode != engine.OUT_ALL:
        out = margin = None
    elif not ops.any():
        margin = np.zeros((n, nt))
    return out, margin, res


def step_line(model, drive: Drive, dt: float, u0, line: int, rows) -> tuple:
    """One line of every scenario from ``u0`` [m/s] over ``[0, dt]`` [s] under ``drive``,
    as a step of a plant: the home of :meth:`SurgeModel.step_shaft_speed
    <fuzzyship.model.SurgeModel.step_shaft_speed>` and
    :func:`fuzzyship.envs.step_speeds`.

    Returns ``(speed, left, res)``: the final speeds ``(n,)``, a bound's moved outward
    by its margin for the run (:data:`fuzzyship.blend.WIDENING`; a zero margin moves
    nothing), so that a bound stepped from its own previous value stays one, and not
    clipped to the range; whether each unwidened final speed is outside the line's
    range (the range shifted by the line's current: under a held drive the speed is
    monotone, so it left the range in the step); and the run's per-trajectory fields
    ``(n, len(engine.RESULT_FIELDS))``, for the caller's messages. A run that did not
    finish raises, as :func:`run_lines` does.
    """
    t = np.array([0.0, float(dt)])
    _, _, res = run_lines(model, drive, t, np.ascontiguousarray(u0, dtype=float), (line,),
                          mode=engine.OUT_FINAL, rows=rows)
    res = res[0]
    raw = res[:, 0]
    speed = raw
    direction = blend.WIDENING[line]
    if direction:
        margin = res[:, 1]
        speed = np.where(margin > 0.0, engine.outward(raw + direction * margin, direction),
                         raw)
    lo, hi = model.speed_range
    shift = np.asarray(rows, dtype=float)[:, line, engine.U_SHIFT]
    left = (raw < lo + shift) | (raw > hi + shift)
    return speed, left, res


def _switches_across(model, drive, when: float, speed: float) -> bool:
    """Whether a user's law, at the time ``when`` [s] a run stopped for want of steps,
    jumps at the speed ``speed`` [m/s] from accelerating the ship to braking it (or
    back): the slide of a bang-bang law, which the kernel's count of sign flips misses
    when the force on one side is weak (long steps there reset it)."""
    law = drive.python if drive.python is not None else (
        drive.law if drive.kind == engine.FORCE_NJIT else None)
    if law is None:
        return False
    lo, hi = model.speed_range

    def net_change(step):  # the net force just below and just above the speed [N]
        below, above = max(speed - step, lo), min(speed + step, hi)
        net = [float(np.ravel(law(when, u))[0]) - float(model.curve(u))
               for u in (below, above)]
        return net[0] * net[1] < 0.0, abs(net[1] - net[0])

    # (wider than where the slide stopped the run, a few steps' motion from the switch)
    step = 1e-4 * max(1.0, abs(speed))
    try:
        with np.errstate(all="ignore"):
            (flips, wide), (flips_near, near) = net_change(step), net_change(0.1 * step)
    except Exception:  # the law's own errors belong to the run, not to this diagnosis
        return False
    # a jump keeps its size as the two speeds close in; a steep smooth law's shrinks
    return flips and flips_near and near > 0.5 * wide


def _raise_on_status(model, res, drive, lines, rows) -> None:
    status = res[..., 6]
    if not np.any(status):
        return
    k, i = (int(x[0]) for x in np.nonzero(status))
    code = int(status[k, i])
    where = f"the {TRAJECTORIES[int(lines[k])]} speed of scenario {i}"
    when, speed = float(res[k, i, 8]), float(res[k, i, 9])
    what = drive.label + (f" {drive.name}" if drive.name else "")
    line = int(lines[k])
    shift = float(rows[0 if rows.shape[0] == 1 else i, line, engine.U_SHIFT])
    if code in (1, 3):  # a slide along a jump of the line: chattering, or steps run out
        jump = blend.line_jump(model.table, line, speed - shift)
        if jump:
            steps = engine.CHATTER_STEPS if code == 3 else MAX_STEPS
            raise ParameterError(
                f"{where} slides along u = {speed:.6g} m/s (at t = {when:.9g} s): the "
                f"{blend.LINE_NAMES[line]} resistance line jumps there by {jump:.4g} N (a "
                f"membership with a ramp of zero width), and the force ({what}) lies "
                f"between its two sides, so each integration step would have to straddle "
                f"the jump ({steps} steps did). Give the memberships ramps of some width "
                "there")
    if code == 1 and _switches_across(model, drive, when, speed):
        code = 3  # a slide the kernel's count missed (a weak force on one side)
    if code == 3:
        raise ParameterError(
            f"{what} chatters: it jumps at u = {speed:.6g} m/s (at t = {when:.9g} s, "
            f"{where}) across the resistance there, so the net force T - R switches sign "
            "at that speed, the speed slides along it, and "
            f"each integration step would have to straddle the switch ({engine.CHATTER_STEPS} "
            "steps did). This is a discontinuous (bang-bang) law, not fast dynamics. "
            "Add hysteresis (switch on at one speed, off at a higher one), smooth the law "
            "(e.g. a tanh or a linear ramp across the switching speed, or SpeedFeedback with "
            "thrust_limits), or rate-limit the thrust"
        )
    if code == 1:
        m, a = model.total_mass, model.table.max_slope
        raise ParameterError(
            f"integration of {where} needed more than {MAX_STEPS} steps (stopped at t = "
            f"{when:.9g} s, u = {speed:.9g} m/s): the dynamics are too fast for this horizon "
            f"(time constant about {m / a:.3g} s), or the thrust varies faster than the ship "
            "responds. Shorten t, check the mass, or smooth the thrust"
        )
    raised = " (or raised an exception, which a compiled law reports as NaN)" if (
        drive.kind == engine.FORCE_NJIT) else ""
    raise ParameterError(
        f"{where} became non-finite at t = {when:.9g} s (u = {speed:.9g} m/s): {what} gave a "
        f"non-finite force [N]{raised} or the speed overflowed"
    )


#: Right-hand sides [-] the exact reference may evaluate on one piece of its solve (a
#: stretch between programme corners) before it gives up: a base of about 50,000 DOP853
#: steps, several seconds of work where a ship's run takes hundreds, and
#: :data:`REFERENCE_CALLS_PER_OUTPUT` more per output time in the piece (a thrust that
#: interpolates noisy samples kinks at every one).
REFERENCE_CALLS = 600_000
REFERENCE_CALLS_PER_OUTPUT = 1_000


class _ReferenceBudget(Exception):
    """Raised inside the reference's right-hand side when it has used its budget."""

    def __init__(self, time, speeds):
        super().__init__(time)
        self.time = float(time)
        self.speeds = speeds


def reference_speed(model, drive: Drive, t, u0, nominal=None) -> np.ndarray:
    """Exact non-linear speeds by solve_ivp (DOP853, rtol 1e-11), all scenarios at once.

    ``nominal`` is the nominal line's parameter rows ``(rows, U_FIELDS)``
    (:func:`fuzzyship.uncertainty.line_rows`): with uncertainty the reference is the
    mid-parameter ship.

    Independent of the engine on purpose: it is what the engine is checked against.
    The scenarios are decoupled, so one system of ``n`` equations is solved; the error
    control then follows the most demanding scenario. The solve restarts at every
    corner of the thrust programme, so no step straddles one. Returns ``(n, len(t))``.
    """
    curve = model.curve
    if nominal is None:
        nominal = line_rows(model)[:, 0]
    par = np.broadcast_to(nominal, (len(u0), engine.U_FIELDS))
    m, k = par[:, engine.U_MPOS], par[:, engine.U_KPOS]
    d, c = par[:, engine.U_FORCE], par[:, engine.U_SHIFT]
    prop = model.propeller
    if prop is not None and drive.kind == engine.FORCE_PROPELLER:
        w, ded = float(1 - par[0, engine.U_W1]), float(1 - par[0, engine.U_TPOS])
        if par.shape[0] > 1 and not (np.all(par[:, engine.U_W1] == par[0, engine.U_W1])
                                     and np.all(par[:, engine.U_TPOS] == par[0, engine.U_TPOS])):
            raise ParameterError("the exact reference takes one wake fraction and thrust "
                                 "deduction for all scenarios")
        prop = dataclasses.replace(prop, wake_fraction=w, thrust_deduction=ded)
    lo, hi = curve.domain
    scale = max(1.0, *(abs(x) for x in model.speed_range))

    calls = [0, 0]  # right-hand sides of this piece of the solve, and its budget

    # trial stages may step a little past a table's end: evaluate R at the end there,
    # and let the event below decide whether the solution itself left
    def rhs(tt, y, within):
        calls[0] += 1
        if calls[0] > calls[1]:
            raise _ReferenceBudget(tt, y)
        force = evaluate(drive, model, tt, y, within, propeller=prop, current=c)
        return (force - k * curve(np.clip(y - c, lo, hi)) + d) / m

    slack = 1e-9 * scale  # a start exactly at the end is inside

    def leave(tt, y):
        return float(np.min(np.minimum(y - c - lo, hi - y + c))) + slack

    leave.terminal = True
    leave.direction = -1
    bounded = math.isfinite(lo) or math.isfinite(hi)
    corners = drive.stops[(drive.stops > t[0]) & (drive.stops < t[-1])]
    edges = np.concatenate([[t[0]], np.unique(corners), [t[-1]]])
    out = np.empty((len(u0), len(t)))
    out[:, 0] = u0
    y0 = np.asarray(u0, dtype=float)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        inside = (t > a) & (t <= b)
        # each piece evaluates the programme on its own segment, one-sided at its ends
        def piece(tt, y, mid=0.5 * (a + b)):
            return rhs(tt, y, mid)

        calls[0] = 0
        calls[1] = REFERENCE_CALLS + REFERENCE_CALLS_PER_OUTPUT * int(inside.sum())
        try:
            sol = integrate.solve_ivp(
                piece, (a, b), y0, method="DOP853",
                t_eval=t[inside] if inside.any() else None, rtol=1e-11,
                atol=1e-13 * scale, events=leave if bounded else None,
                dense_output=not inside.any(),
            )
        except _ReferenceBudget as stop:
            speeds = np.asarray(stop.speeds, dtype=float)
            reason = (
                f"the exact reference (solve_ivp, DOP853, rtol 1e-11) did not finish: "
                f"{calls[1]:,} evaluations took it only to t = {stop.time:.6g} s of "
                f"[{float(t[0]):.6g}, {float(t[-1]):.6g}] s, at speeds "
                f"{float(speeds.min()):.6g} to {float(speeds.max()):.6g} m/s; the thrust "
                f"({drive.label}) or R is that steep or rough there (a thrust callable "
                "that interpolates noisy samples kinks at each: give them as an array over "
                "t, whose corners the reference restarts at; a power law with an exponent "
                "below 1 has an infinite slope at 0)")
            raise ReferenceFailure(reason + ". Simulate without reference=True: the bounds "
                                   "do not need it", reason) from None
        if sol.status != 0 or (inside.any() and sol.y.shape[1] != int(inside.sum())):
            fired = sol.t_events[0] if sol.t_events else []
            when = float(fired[0]) if len(fired) else float(sol.t[-1]) if len(sol.t) else a
            if not len(fired):  # the solver itself failed: nothing left the domain
                reason = (f"the exact reference (solve_ivp, DOP853, rtol 1e-11) failed at "
                          f"t = {when:.6g} s: {str(sol.message).rstrip('.')}")
                raise ReferenceFailure(
                    reason + ". Check the mass and the resistance curve, or simulate without "
                    "reference=True: the bounds do not need it", reason)
            raise DomainError(
                f"the exact reference left the resistance curve's domain [{float(lo)!r}, "
                f"{float(hi)!r}] m/s at t = {when:.6g} s; the curve is not extrapolated, so "
                "shorten t or change the thrust"
            )
        if inside.any():
            out[:, inside] = sol.y
        y0 = sol.y[:, -1] if inside.any() and sol.t[-1] == b else sol.sol(b)
    return out


def _exits(res, names, speed_range, shifts) -> list[DomainExit]:
    """The first exit of each trajectory, recorded at the end of its range that it
    crossed, as :mod:`fuzzyship.bounds` records it (the engine keeps the speed its step
    reached beyond the end, an extrapolation)."""
    lo, hi = speed_range
    exits = []
    for k, name in enumerate(names):
        for i in np.flatnonzero(np.isfinite(res[k, :, 4])):
            shift = float(shifts[min(i, shifts.shape[0] - 1), k])
            end = hi + shift if res[k, i, 5] > 0.5 * (lo + hi) + shift else lo + shift
            exits.append(DomainExit(int(i), name, float(res[k, i, 4]), end))
    order = {"lower": 0, "upper": 1, "nominal": 2}
    return sorted(exits, key=lambda e: (order[e.trajectory], e.scenario))


def _prepare(model, thrust, t, u0, shaft_speed, current=None):
    t = check_times(t)
    if u0 is None:
        raise ParameterError("u0 is required: the initial speed(s) [m/s]")
    _real("u0", u0)
    for name, value in (("thrust", thrust), ("shaft_speed", shaft_speed)):
        if value is not None and not callable(value) and not hasattr(value, "times"):
            _real(name, value)
    if current is None:
        u0 = model.check_speed(u0, "u0")
    else:
        # the lines hold where the speed through the water u - current is in the range
        u0 = check_finite("u0", u0)
    if u0.ndim > 1:
        raise ParameterError(f"u0 must be a number or a 1-D array, got shape {u0.shape}")
    n = None if u0.ndim == 0 else len(u0)
    if current is not None:
        water = u0 - _per_scenario("current", current, n, t.size)
        try:
            model.check_speed(water, "u0 - current")
        except DomainError as exc:
            lo, hi = model.speed_range
            reported = float(water[(water < lo) | (water > hi)].ravel()[0])  # as named
            if not reported < 0.0 <= lo:
                raise
            raise DomainError(
                f"{exc}: the speed through the water u - current is negative there, and the "
                "range has no astern part (a following current needs a speed_range that "
                "starts below 0, with an astern regime)") from None
    return t, u0, n, as_drive(model, thrust, shaft_speed, t, n)


def _per_scenario(name: str, value, n, nt=None) -> np.ndarray:
    """A known disturbance or current: a number, or one per scenario (shape ``(n,)``);
    ``nt`` output times tell a history over them from a wrong count of scenarios."""
    x = check_finite(name, _real(name, value))
    if x.ndim == 0 or (n is not None and x.shape == (n,)):
        return x
    expected = "a number" if n is None else f"a number or shape ({n},), one per scenario"
    hint = ""
    if x.ndim >= 1 and x.shape[-1] == nt:  # one value per output time: a history
        hint = {"disturbance": "; a known force that varies in time can be added to the "
                               "thrust samples or callable (with a thrust drive), and one "
                               "within bounds is Uncertainty(disturbance_force=(low, high))",
                "current": "; a current that varies in time within bounds is "
                           "Uncertainty(current=(low, high))"}[name]
    raise ParameterError(f"{name} must be {expected} [{_UNITS[name]}], got shape {x.shape}"
                         f"{hint}")


_UNITS = {"disturbance": "N", "current": "m/s"}

#: What :func:`simulate` does at an exit from the speed range (as :meth:`SurgeModel.step`).
_EXIT_MODES = ("warn", "clip", "raise")


def simulate(
    model,
    thrust=None,
    t=None,
    u0=None,
    *,
    shaft_speed=None,
    rpm=None,
    reference: bool = False,
    on_exit: str = "warn",
    rtol: float = None,
    outputs: str = "all",
    uncertainty=None,
    disturbance=None,
    current=None,
    breakpoints=None,
    max_step=None,
) -> SimulationResult:
    """Simulate the surge model: nominal speed with guaranteed lower/upper bounds.

    Parameters
    ----------
    model : SurgeModel
    thrust : float, array_like, Programme, SpeedFeedback or callable ``f(t, u)``
        Net surge force [N]: a constant; one per scenario (shape ``(n,)`` or
        ``(n, 1)``; when ``n == len(t)`` only ``(n, 1)``, as ``(n,)`` could also be
        samples); samples over ``t`` (shape ``(len(t),)``, or ``(n, len(t))`` /
        ``(1, len(t))`` for ``n`` scenarios), joined linearly; a
        :class:`~fuzzyship.programme.Programme` of corners, where a repeated time is a
        jump; the built-in
        :class:`~fuzzyship.controllers.SpeedFeedback`; a ``numba.njit`` function
        ``f(t, u)`` of two floats, run compiled; or any callable of time [s] and speed
        [m/s] for state feedback. A Python callable of a batch run is called once per
        integration stage and line (nominal, lower, upper) for all scenarios, with
        ``t`` and ``u`` arrays of shape ``(n,)`` (one time per scenario: each
        trajectory keeps its own clock), and returns a number or an array of that
        shape; a scalar run calls it with floats. It must be a function of ``(t, u)``
        alone, keeping no state between calls (no integrator, no call counter, no
        random draws): a probe (:func:`~fuzzyship.programme.check_stateless`) refuses
        one whose force at one ``(t, u)`` changes with the calls in between.
    t : array_like
        Output times [s], strictly increasing.
    u0 : float or array_like
        Initial speed(s) [m/s], inside the speed range; shape ``(n,)`` runs ``n``
        scenarios at once.
    shaft_speed : float, array_like, Programme or callable, optional
        Shaft speed [rev/s] instead of ``thrust``, in any of ``thrust``'s forms but
        :class:`~fuzzyship.controllers.SpeedFeedback` (a callable is ``t -> n``, or a
        feedback law ``(t, u) -> n`` with two required arguments); needs
        ``model.propeller``, which turns it into net thrust at each line's own speed.
        Use :func:`~fuzzyship.propulsion.rpm_to_rev_per_s` for a shaft speed in rpm.
        Beyond the propeller's ``max_rpm``, a constant, samples or a Programme are
        refused (a DomainError), but a callable's values are only seen inside the
        integration and are held at the limit there (as the propeller's
        ``thrust_function`` does): check a callable's range yourself.
    rpm : float, array_like, Programme or callable, optional
        Deprecated: the shaft speed [rev/min]; pass ``shaft_speed=rpm/60`` instead. It
        still works, with a :class:`~fuzzyship.errors.DeprecatedSpellingWarning`;
        giving both is a :class:`~fuzzyship.errors.ParameterError`.
    reference : bool
        Also solve the exact non-linear model with ``solve_ivp`` (DOP853, rtol 1e-11);
        :class:`~fuzzyship.errors.ReferenceFailure` if that solver fails or uses its
        budget (:data:`REFERENCE_CALLS` right-hand sides per stretch between programme
        corners, and :data:`REFERENCE_CALLS_PER_OUTPUT` more per output time).
    rtol : float, optional
        Relative tolerance [-] of the integrator (default :data:`RTOL`, 1e-9). At any value
        the bounds are widened by the numerical margin (proved for thrust and
        shaft-speed programmes and ``SpeedFeedback``, else the accumulated error
        estimate times :data:`MARGIN_SAFETY`); a looser
        tolerance is faster and widens them a little.
    on_exit : {'warn', 'clip', 'raise'}
        What to do when a trajectory (the nominal or a bound, of any scenario) leaves the
        speed range (with a ``current``, the range shifted by it), where no line bounds R
        and the blend beyond is only an extrapolation. In every mode it is stopped where
        it crosses the range's end and *held* there while its net force points outward,
        and released when the force turns back inward (the projected, saturated
        dynamics, as :meth:`SurgeModel.step` with the same ``on_exit``); nothing is
        extrapolated. The first exit of each trajectory is in ``result.exits``, and
        ``result.valid`` is False from a bound's exit on. ``'warn'`` (default) also emits
        a :class:`~fuzzyship.errors.DomainWarning`; ``'clip'`` is silent; ``'raise'``
        raises a :class:`~fuzzyship.errors.DomainError` when a bound leaves (a nominal
        that leaves alone is warned about).
    outputs : {'all', 'summary', 'final'}
        Keep every output time (default); only the final value, minimum and maximum of
        each line per scenario; or only the final value. The last two allocate nothing
        per output time, so memory is O(scenarios); ``reference=True`` still returns
        the exact speed at every output time, shape ``(n, len(t))``.
    uncertainty : Uncertainty or mapping, optional
        Interval parameters (default: ``model.uncertainty``). The bounds then enclose
        the speed of every ship of the family: any constant resistance factor, mass,
        wake fraction and thrust deduction in their intervals, and any disturbance and
        current histories within their bounds (``docs/uncertainty.md``). The nominal is
        the mid-parameter ship, and so is the exact ``reference``.
    disturbance : float or array_like of shape (n,), optional
        A known constant extra force on the hull [N] (wind, waves), added to the thrust;
        one per scenario for shape ``(n,)``. The quantity
        :attr:`Uncertainty.disturbance_force` bounds.
    current : float or array_like of shape (n,), optional
        A known constant current [m/s], the water's speed along the ship: R (and a
        propeller's inflow) acts on ``u - current``, so ``u0 - current`` must be in the
        speed range and each line holds while its speed minus the current stays there
        (``result.exits`` and ``result.valid`` use that shifted range). One per scenario
        for shape ``(n,)``. The quantity :attr:`Uncertainty.current` bounds.
    breakpoints : array_like, optional
        Times [s] at which the thrust may jump or kink, for a force the engine cannot
        see into (a callable): one list for all scenarios, or one per scenario (shape
        ``(n, k)``, or a sequence of ``n`` sequences), pooled. No integration step
        crosses one, and a callable is evaluated one-sided on each side of it, so a
        jump there is never straddled. Programme corners are breakpoints already.
    max_step : float, optional
        Longest integration step [s] (default: none). Together with ``breakpoints``
        it is the contract for a callable thrust: a feature of the thrust between
        breakpoints that lasts longer than about ``max_step`` is seen (a pulse is not
        skipped, a fast periodic thrust is not aliased once ``max_step`` resolves its
        period). It does not make a callable's margin a proof
        (``result.rigorous`` stays False, see ``docs/margin.md``).

    Returns
    -------
    SimulationResult
    """
    if type(on_exit) is not str or on_exit not in _EXIT_MODES:
        raise ParameterError(f"on_exit must be one of {_EXIT_MODES}, got {on_exit!r}")
    if outputs not in OUTPUTS:
        raise ParameterError(f"outputs must be one of {list(OUTPUTS)}, got {outputs!r}")
    shaft_speed = shaft_speed_argument(shaft_speed, rpm)
    t, u0, n, drive = _prepare(model, thrust, t, u0, shaft_speed, current)
    declared = _check_breakpoints(breakpoints, t, n)
    max_step = _check_max_step(max_step)
    if declared is not None and declared.size:
        drive = dataclasses.replace(drive, stops=np.union1d(drive.stops, declared))
    scalar = n is None
    u_start = np.atleast_1d(u0).astype(float)
    mode = OUTPUTS[outputs]
    if uncertainty is None:
        uncertainty = model.uncertainty
    elif not isinstance(uncertainty, Uncertainty):
        uncertainty = Uncertainty.from_mapping(uncertainty)
    # the closed-form band is the model's alone: a known force or current keeps it, an
    # interval parameter (even a point one, k or m off the model's) does not
    band_known = uncertainty is None or uncertainty.empty
    if disturbance is not None or current is not None:
        # a known disturbance or current is a point interval: it shifts the family's
        # (docs/uncertainty.md), so the bounds and the nominal include it
        uncertainty = (uncertainty if uncertainty is not None else Uncertainty()).shifted(
            None if disturbance is None else _per_scenario("disturbance", disturbance, n,
                                                           t.size),
            None if current is None else _per_scenario("current", current, n, t.size))
    if uncertainty is not None:
        uncertainty.check(model, u_start)
    check_callable_shaft_speed(drive, uncertainty)
    # a callable with state describes no ODE; probed after the cheap refusals, as the
    # probe calls the user's law some 200 times
    check_stateless(drive, float(t[0]), float(t[-1]), u_start, model.speed_range)
    rows = line_rows(model, uncertainty)
    if drive.kind == engine.FORCE_NJIT and u_start.size:
        _check_njit_value(drive, float(t[0]), float(u_start[0]))
    speeds, margin, res = run_lines(model, drive, t, u_start, (0, 1, 2), rtol=_check_rtol(rtol),
                                    mode=mode, rows=rows, hold=True, max_step=max_step)
    if drive.python is not None or drive.kind == engine.FORCE_NJIT:
        _refuse_crossed_bounds(drive, speeds, res, t)
    rigour = _rigour(model, drive, declared is not None, max_step is not None, res,
                     uncertainty)
    ref = reference_speed(model, drive, t, u_start, rows[:, 0]) if reference else None
    exits = _exits(res, TRAJECTORIES, model.speed_range, rows[:, :, engine.U_SHIFT])
    if exits:
        bound_exits = [e for e in exits if e.trajectory != "nominal"]
        message = exits_message(exits, model.speed_range)
        if on_exit == "raise" and bound_exits:
            raise DomainError(message)
        if on_exit != "clip":
            warnings.warn(message, DomainWarning, stacklevel=3)
    band = model.band(t, t0=t[0]) if band_known else np.full(t.shape, np.nan)

    def shape(a):
        return None if a is None else a[0] if scalar else a

    # the engine's per-trajectory values are unwidened: widen them by the largest
    # common margin of the run, which covers the margin at every time (clipped to the
    # range where a bound's own margin keeps it inside, as the engine does); a current
    # shifts the range in which each line bounds R
    largest = np.maximum(res[1, :, 1], res[2, :, 1])
    r_lo, r_hi = model.speed_range
    shifts = rows[:, :, engine.U_SHIFT]  # (rows, 3)
    lo_low, hi_high = r_lo + shifts[:, 1], r_hi + shifts[:, 2]

    def lines(field):
        low, high = res[1, :, field], res[2, :, field]
        # the widening rounded outward (docs/margin.md §6)
        down = np.where(largest > 0, engine.outward(low - largest, -1.0), low)
        up = np.where(largest > 0, engine.outward(high + largest, 1.0), high)
        low = np.where(low - res[1, :, 1] >= lo_low, np.maximum(down, lo_low), down)
        high = np.where(high + res[2, :, 1] <= hi_high, np.minimum(up, hi_high), up)
        return Lines(shape(res[0, :, field]), shape(low), shape(high))

    nominal = lower = upper = None
    if speeds is not None:
        nominal, lower, upper = speeds
    summary = mode != engine.OUT_FINAL
    final = lines(0) if speeds is None else Lines(*(shape(a[:, -1]) for a in speeds))
    return SimulationResult(
        t=t,
        nominal=shape(nominal),
        lower=shape(lower),
        upper=shape(upper),
        band=band,
        reference=None if ref is None else shape(ref),
        exits=tuple(exits),
        numerical_margin=shape(margin) if margin is not None else shape(largest),
        model=model,
        outputs=outputs,
        final=final,
        uncertainty=uncertainty,
        shifts=shifts,
        minimum=lines(2) if summary else None,
        maximum=lines(3) if summary else None,
        steps=shape(res[:, :, 7].astype(np.int64).T).T if not scalar
        else res[:, 0, 7].astype(np.int64),
        rigorous=not rigour,
        rigour=rigour,
    )


def _check_breakpoints(breakpoints, t, n):
    """Declared breakpoints [s] strictly inside ``(t[0], t[-1])``, sorted and pooled over
    scenarios; None when none were declared (an empty list is a declaration)."""
    if breakpoints is None:
        return None
    _real("breakpoints", breakpoints)
    ragged = (n is not None and isinstance(breakpoints, (list, tuple)) and len(breakpoints) == n
              and n > 0 and all(np.ndim(b) == 1 for b in breakpoints))
    if ragged:
        parts = [check_finite(f"breakpoints[{i}]", b) for i, b in enumerate(breakpoints)]
        arr = np.concatenate(parts) if parts else np.zeros(0)
    else:
        arr = check_finite("breakpoints", breakpoints)
        if arr.ndim == 2 and n is not None and arr.shape[0] in (1, n):
            arr = arr.ravel()
        elif arr.ndim > 1:
            expected = "1-D" if n is None else f"1-D, or ({n}, k) one row per scenario"
            raise ParameterError(
                f"breakpoints must be {expected} times [s], got shape {arr.shape}")
    arr = np.unique(np.atleast_1d(arr).astype(float))
    return arr[(arr > t[0]) & (arr < t[-1])]


def _check_max_step(max_step):
    if max_step is None:
        return None
    _real("max_step", max_step)
    if isinstance(max_step, bool) or not isinstance(max_step, (int, float, np.integer,
                                                               np.floating)):
        raise ParameterError(f"max_step must be a number [s], got {max_step!r}")
    value = float(max_step)
    if not (0.0 < value < math.inf):
        raise ParameterError(f"max_step must be finite and > 0 [s], got {max_step!r}")
    return value


#: How far [m/s, per max(1, |u|)] a user law's lower bound may end above its upper one
#: before :func:`simulate` refuses the run: the estimated margins are of 1e-9.
CROSSING_SLACK = 1e-7


def _refuse_crossed_bounds(drive, speeds, res, t) -> None:
    """Refuse the run of a user's law whose lower bound lies above its upper bound while
    both are in the range. The line of more resistance is never faster under one
    function of ``(t, u)``, so either the law kept a state the probe before the run did
    not see (a controller sampled once per period that saturated there), or it jumps or
    pulses between the integration steps, and the two bounds' steps saw it differently
    (an undeclared pulse). Either way the result bounds nothing."""
    fields = engine.RESULT_FIELDS
    until = np.minimum(res[1, :, fields.index("exit_time")],
                       res[2, :, fields.index("exit_time")])  # (n,): both bounds hold
    if speeds is not None:
        low, high = speeds[1], speeds[2]  # (n, nt)
        held = np.asarray(t)[None, :] <= until[:, None]
    else:  # final or summary outputs: the ends
        low, high = res[1, :, fields.index("final")][:, None], \
            res[2, :, fields.index("final")][:, None]
        held = (np.asarray(t)[-1] <= until)[:, None]
    crossed = held & (low - high > CROSSING_SLACK * np.maximum(1.0, np.abs(high)))
    if not np.any(crossed):
        return
    i, j = (int(x[0]) for x in np.nonzero(crossed))
    when = float(np.asarray(t)[j]) if speeds is not None else float(np.asarray(t)[-1])
    raise ParameterError(
        f"{drive.label} {drive.name}: the lower bound ({float(low[i, j])!r} m/s) ended above "
        f"the upper bound ({float(high[i, j])!r} m/s) at t = {when!r} s in scenario {i}, "
        "and the result bounds nothing. Under one function of (t, u) the line of more "
        "resistance is never faster, so either the law keeps a state between calls (a "
        "controller sampled once per period, say), which belongs in your own loop over "
        "model.step, or it jumps or pulses between integration steps that the two bounds "
        "saw differently: declare its jump times with breakpoints= and its shortest "
        "feature with max_step=")


def _check_njit_value(drive, t0: float, u0: float) -> None:
    """Call a compiled user force once from Python: a wrong return type or an exception
    is reported naming the function and the time, before the engine compiles it in."""
    try:
        value = drive.law(t0, u0)
    except Exception as exc:  # the user's code
        raise ParameterError(
            f"{drive.label} {drive.name} raised {type(exc).__name__}: {exc} at t = {t0!r} s, "
            f"u = {u0!r} m/s"
        ) from exc
    if (isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer,
                                                                       np.floating))
            or not math.isfinite(float(value))):
        raise ParameterError(
            f"{drive.label} {drive.name} returned {value!r} at t = {t0!r} s, u = {u0!r} m/s; "
            "it must return one finite real number, the force [N]"
        )


def _rigour(model, drive, declared: bool, limited: bool, res, uncertainty=None) -> str:
    """Why the run's bounds are not a proof, or "" when they are (docs/margin.md; a
    current interval's worst case, docs/uncertainty.md §3)."""
    reasons = []
    current = "" if uncertainty is None else current_interval_reason(model, uncertainty)
    if current:
        reasons.append(current)
    proved = res[1:, :, engine.RESULT_FIELDS.index("proved")]
    if drive.python is not None or drive.kind == engine.FORCE_NJIT:
        reason = ("user callable: the engine cannot see inside it"
                  if not drive.label.startswith("SpeedFeedback") else
                  f"{drive.label}: a Python callable, whose margin is the error estimate")
        if declared and limited:
            reason += (" (breakpoints and max_step declared: no step crosses a declared "
                       "jump or is longer than max_step, but the margin is an estimate)")
        reasons.append(reason)
    elif drive.kind not in engine.PROVED_FORCES:
        reasons.append(f"{drive.label}: the proved margin does not cover this force kind "
                       "yet; the margin is the error estimate")
    elif drive.kind == engine.FORCE_PROPELLER and np.any(np.asarray(drive.params)[7:] != 0):
        degree = int(np.flatnonzero(np.asarray(drive.params)[4:])[-1])
        reasons.append(f"{drive.label}: a K_T polynomial of degree {degree} >= 3 gives a thrust "
                       "that is not a polynomial in the shaft speed (terms a^j/|n|^(j-2)); "
                       "the proved margin covers degree <= 2, so the margin is the error "
                       "estimate")
    elif drive.kind == engine.FORCE_FEEDBACK and drive.params.size > engine.FEEDBACK_PARAMS:
        reasons.append(f"{drive.label} with PropellerLimits: limits that move with the "
                       "speed; the proved margin covers constant limits, so the margin is "
                       "the error estimate")
    elif drive.kind == engine.FORCE_FEEDBACK and float(drive.params[0]) < 0.0:
        reasons.append(f"{drive.label}: a negative gain makes the thrust grow with speed; "
                       "the proved margin covers gains >= 0, so the margin is the error "
                       "estimate")
    reasons += model.proof_gaps  # what no input of this model can be proved with
    if not reasons and proved.size and not np.all(proved == 1.0):
        k, i = (int(x[0]) for x in np.nonzero(proved != 1.0))
        reasons.append(
            f"the {('lower', 'upper')[k]} bound of scenario {i} took a step the proof does "
            "not cover (its speed crossed a kink of the blend without being monotone, or "
            "left the range; or its shaft speed changed sign inside it, or it needed more than "
            f"{engine.MAX_CUTS} splits at kinks, or the force grew too fast with speed "
            f"over it, after up to {engine.PROOF_RETRIES} retries of such steps at half "
            "length; docs/margin.md §2, §3, §8, §9); the margin is the estimate from there "
            "on")
    return "; ".join(reasons)


def nominal_only(model, thrust=None, t=None, u0=None, *, shaft_speed=None,
                 rpm=None) -> np.ndarray:
    """The nominal speed [m/s] alone, without bounds, checks or reference.

    For inner loops (tuning, optimisation) where only the nominal is wanted; it uses
    the same engine as :func:`simulate`.

    Parameters
    ----------
    model : SurgeModel
    thrust : float, array_like, Programme, SpeedFeedback or callable, optional
        Net surge force [N], as for :func:`simulate`.
    t : array_like
        Output times [s], strictly increasing.
    u0 : float or array_like
        Initial speed(s) [m/s].
    shaft_speed : float, array_like, Programme or callable, optional
        Shaft speed [rev/s] instead of ``thrust``, as for :func:`simulate`.
    rpm : float, array_like, Programme or callable, optional
        Deprecated: the shaft speed [rev/min]; pass ``shaft_speed=rpm/60`` instead.

    Returns
    -------
    ndarray
        Nominal speed [m/s], ``(len(t),)`` or ``(n, len(t))``.
    """
    shaft_speed = shaft_speed_argument(shaft_speed, rpm)
    t, u0, n, drive = _prepare(model, thrust, t, u0, shaft_speed)
    # the mid-parameter nominal of the model's intervals is the engine's, not Python's
    check_callable_shaft_speed(drive, model.uncertainty)
    check_stateless(drive, float(t[0]), float(t[-1]), np.atleast_1d(u0), model.speed_range)
    speeds, _, _ = run_lines(model, drive, t, np.atleast_1d(u0).astype(float), (0,))
    return speeds[0, 0] if n is None else speeds[0]


callable_module(__name__, simulate)  # fs.simulate(...) and fs.simulate.<name> both work (api.py)


def _method_signature():
    """:func:`simulate`'s signature and docstring, with ``self`` for ``model``, on
    SurgeModel.simulate: it passes its keywords on, and help() and tooltips should show
    them (one home for them: this function's)."""
    from .model import SurgeModel

    signature = inspect.signature(simulate)
    first = inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD)
    method = SurgeModel.simulate
    method.__signature__ = signature.replace(
        parameters=[first, *list(signature.parameters.values())[1:]])
    if simulate.__doc__:  # python -OO strips docstrings
        method.__doc__ = simulate.__doc__.replace("    model : SurgeModel\n", "", 1).replace(
            "Simulate the surge model:",
            "Simulate this model (:func:`fuzzyship.simulate.simulate`):", 1)


_method_signature()
