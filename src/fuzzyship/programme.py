"""Thrust programmes: every way a user can drive the surge model, as the engine needs it.

A *drive* is what :mod:`fuzzyship.engine` integrates against. :func:`as_drive` turns
the ``thrust=`` or ``shaft_speed=`` argument of :func:`fuzzyship.simulate` into one:

======================================  =============================================
given                                   runs as
======================================  =============================================
a number, or one per scenario ``(n,)``  a constant programme (compiled)
samples over ``t`` ``(nt,)``,            a piecewise-linear programme through the
``(n, nt)`` or ``(1, nt)``               samples, kept only at its corners (compiled)
:class:`Programme` ``(times, values)``  a piecewise-linear programme; a repeated time
                                        is a true jump (compiled)
``shaft_speed=`` any of the above       the model's propeller at that shaft speed
                                        [rev/s] (compiled)
:class:`~fuzzyship.controllers.         the speed feedback law, with a constant or
SpeedFeedback`                          :class:`Programme` reference and constant
                                        limits (compiled)
a ``numba.njit`` function ``f(t, u)``   compiled into the engine's loop (first use of
                                        each function compiles it)
any other callable ``f(t, u)``          called from Python, once per integration stage
                                        for all trajectories together
======================================  =============================================

A steps ends at every corner time of a programme, so a jump or a kink in time is
never straddled.

The deprecated ``rpm=`` [rev/min] is turned into the same ``shaft_speed=`` [rev/s] by
:func:`shaft_speed_argument`, the one place that converts it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numba
import numpy as np

from .controllers import PropellerLimits, ScheduledPI, SpeedFeedback
from .engine import (
    FEEDBACK_PARAMS,
    FORCE_FEEDBACK,
    FORCE_NJIT,
    FORCE_PROGRAMME,
    FORCE_PROPELLER,
    LAW_SIGNATURE,
    no_user_force,
)
from .errors import ParameterError, check_finite, check_real, warn_deprecated
from .propulsion import (
    RPM_DEPRECATED,
    engine_computes_its_thrust,
    require_plain_propeller,
    rev_per_s_to_rpm,
    rpm_to_rev_per_s,
    within_max_shaft_speed,
)

__all__ = ["Programme", "Drive", "as_drive", "python_drive", "check_stateless",
           "SHAFT_SPEED_CALLABLE", "PROBE_SPEEDS", "check_callable_shaft_speed",
           "callable_name", "kept_corners", "shaft_speed_argument", "rpm_as_shaft_speed"]


@dataclass(frozen=True)
class Programme:
    """A piecewise-linear programme of time with corners and true jumps.

    Parameters
    ----------
    times : sequence of float
        Corner times [s], non-decreasing. A time given twice is a jump: the value
        switches there from the first of its two values to the second.
    values : array_like
        Values at the corners, shape ``(len(times),)`` for one programme or
        ``(n, len(times))`` for one per scenario; the unit is that of what the
        programme drives (thrust [N], shaft speed [rev/s] with ``shaft_speed=``, or a
        speed reference [m/s]). Before the first and after the last corner the value is
        held.

    Examples
    --------
    A thrust of 0.2 MN that steps to 0.5 MN at 100 s:

    >>> step = Programme([0.0, 100.0, 100.0, 600.0], [2e5, 2e5, 5e5, 5e5])
    """

    times: np.ndarray
    values: np.ndarray

    def __post_init__(self):
        times = check_finite("Programme times", self.times)
        values = check_finite("Programme values", self.values)
        if times.ndim != 1 or times.size < 1:
            raise ParameterError(
                f"Programme times must be a 1-D sequence of at least one time [s], got shape "
                f"{times.shape}"
            )
        if np.any(np.diff(times) < 0):
            k = int(np.flatnonzero(np.diff(times) < 0)[0])
            raise ParameterError(
                f"Programme times must not decrease (a repeated time is a jump), got "
                f"{float(times[k])!r} then {float(times[k + 1])!r} s"
            )
        if np.any(times[2:] == times[:-2]):
            k = int(np.flatnonzero(times[2:] == times[:-2])[0])
            raise ParameterError(
                f"Programme time {float(times[k])!r} s appears three times; a jump repeats "
                "a time once"
            )
        if values.shape[-1:] != times.shape or values.ndim > 2:
            raise ParameterError(
                f"Programme values must have shape ({times.size},) or (n, {times.size}) "
                f"like times, got {values.shape}"
            )
        object.__setattr__(self, "times", _readonly(times))
        object.__setattr__(self, "values", _readonly(values))

    @classmethod
    def hold(cls, times, values) -> Programme:
        """A zero-order hold: ``values[k]`` from ``times[k]`` until ``times[k + 1]``.

        What a sampled controller applies; the last value is held after the last time.

        Parameters
        ----------
        times : array_like
            Sample times [s], strictly increasing.
        values : array_like
            Values held from each time, shape ``(len(times),)`` or ``(n, len(times))``,
            in the unit of the input the programme drives ([N] for ``thrust``,
            [rev/s] for ``shaft_speed``).

        Examples
        --------
        >>> Programme.hold([0.0, 20.0, 40.0], [60.0, 66.0, 72.0])(np.array([19.9, 20.0]))
        array([60., 66.])
        """
        times = check_finite("Programme.hold times", times)
        values = check_finite("Programme.hold values", values)
        if times.ndim != 1 or times.size < 1 or np.any(np.diff(times) <= 0):
            raise ParameterError(
                f"Programme.hold times must be a 1-D, strictly increasing sequence [s], got "
                f"{times.tolist()!r}"
            )
        if values.shape[-1:] != times.shape or values.ndim > 2:
            raise ParameterError(
                f"Programme.hold values must have shape ({times.size},) or (n, {times.size})"
                f" like times, got {values.shape}"
            )
        # every switching time twice: the value jumps there
        corners = np.repeat(times, 2)[1:]
        held = np.repeat(values, 2, axis=-1)[..., :-1]
        return cls(corners, held)

    def __call__(self, t):
        """Value at times ``t`` [s]; right-continuous at a jump."""
        t = check_real("t", t)
        rows = np.atleast_2d(self.values)
        if self.times.size == 1:
            out = np.broadcast_to(rows[:, :1], (rows.shape[0], t.size))
        else:
            k = np.clip(np.searchsorted(self.times, t.ravel(), side="right") - 1, 0,
                        self.times.size - 2)
            t0, t1 = self.times[k], self.times[k + 1]
            with np.errstate(invalid="ignore", divide="ignore"):
                lam = np.clip(np.where(t1 > t0, (t.ravel() - t0) / (t1 - t0), 1.0), 0, 1)
            out = rows[:, k] + lam * (rows[:, k + 1] - rows[:, k])
        out = out.reshape(rows.shape[:1] + t.shape)
        return out[0] if self.values.ndim == 1 else out


def _readonly(a):
    a = np.array(a, dtype=float, order="C")
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class Drive:
    """A force ready for :mod:`fuzzyship.engine` (build it with :func:`as_drive`).

    Attributes
    ----------
    kind : int
        One of the engine's ``FORCE_*`` kinds.
    times, values : ndarray
        The programme's corner times [s] ``(P,)`` and values ``(1 or n, P)``.
    params : ndarray
        Propeller (:attr:`~fuzzyship.propulsion.Propeller.kernel_params`) or feedback
        ``(gain, low, high)`` parameters; with
        :class:`~fuzzyship.controllers.PropellerLimits`, ``(gain, -inf, inf, n_max,
        *kernel_params)`` of its propeller.
    user : numba cfunc or dispatcher
        The engine's handle on the user's law for ``FORCE_NJIT`` (see
        :func:`first_class_law`).
    law : numba dispatcher, SpeedFeedback or None
        The user's ``numba.njit`` law or the built-in feedback itself, for calls from
        Python (checks, references).
    python : callable or None
        A Python callable ``f(t, u)`` [N]; then the engine's lockstep driver is used.
    scalar : bool
        Call ``python`` with one float time and speed at a time (scalar runs).
    stops : ndarray
        Sorted times [s] where steps must end (the programme's corners).
    label : str
        What the user gave, for messages (``"thrust callable"``, ``"shaft speed"``, ...).
    name : str
        The callable's name, for messages.
    shaft_law : bool
        ``python`` is a shaft-speed callable's thrust, through the propeller in Python
        (outside the engine's wake, thrust-deduction and current intervals).
    """

    kind: int
    times: np.ndarray
    values: np.ndarray
    params: np.ndarray = field(default_factory=lambda: np.zeros(1))
    user: object = no_user_force
    law: object = None
    python: Callable | None = None
    scalar: bool = False
    stops: np.ndarray = field(default_factory=lambda: np.zeros(0))
    label: str = "thrust"
    name: str = ""
    shaft_law: bool = False

    def __post_init__(self):
        # fresh C-contiguous float arrays: the kernels are compiled for one array type
        # (the same that model.step makes inside compiled code)
        for name in ("times", "values", "params", "stops"):
            object.__setattr__(self, name, np.array(getattr(self, name), dtype=float,
                                                    order="C"))

    @property
    def compiled(self) -> bool:
        """True when the force runs inside the compiled loop."""
        return self.python is None


def _constant(values, label, kind=FORCE_PROGRAMME, params=None) -> Drive:
    values = np.atleast_1d(np.asarray(values, dtype=float)).reshape(-1, 1)
    return Drive(kind, np.zeros(1), values, np.zeros(1) if params is None else params,
                 label=label)


def _corners(times, values, label, kind=FORCE_PROGRAMME, params=None) -> Drive:
    """A piecewise-linear drive kept at its corners; steps stop at every one of them.

    The first and last times are corners too: the value is held outside them.
    """
    values = np.atleast_2d(values)
    keep = kept_corners(times, values)
    # a jump's two equal times are one stop: a step ends there, and the next one starts
    # on the segment after the jump
    stops = np.unique(times[keep])
    return Drive(kind, np.ascontiguousarray(times[keep]),
                 np.ascontiguousarray(values[:, keep]),
                 np.zeros(1) if params is None else params, stops=stops, label=label)


def kept_corners(times, values) -> np.ndarray:
    """Which times of a piecewise-linear programme are corners, for every row together.

    Parameters
    ----------
    times : ndarray
        Corner times [s] ``(P,)``, non-decreasing (a repeated time is a jump).
    values : ndarray
        Values ``(rows, P)``, in the programme's unit.

    Returns
    -------
    ndarray of bool
        ``(P,)``: the two ends, and every inner time where some row changes slope or
        jumps. The others lie on a straight line and can be dropped.
    """
    keep = np.ones(times.size, bool)
    if times.size > 2:
        keep[1:-1] = _slope_changes(times, np.atleast_2d(values))
    return keep


def _slope_changes(times, values) -> np.ndarray:
    """Inner corners of a piecewise-linear programme where it is not a straight line
    (in any row); both ends of a jump (a repeated time) are corners."""
    change = np.zeros(times.size - 2, dtype=np.bool_)
    _mark_corners(np.ascontiguousarray(times, dtype=float),
                  np.ascontiguousarray(values, dtype=float), change)
    return change


@numba.njit(cache=True)
def _mark_corners(times, values, change):
    """Mark inner sample ``j + 1`` as a corner unless, in every row, it lies on the chord
    of its two neighbours to rounding (a few ulps of the values): dropping it then
    changes the programme by no more than rounding does. A repeated time is a corner."""
    rows, nt = values.shape
    for j in range(nt - 2):
        if times[j + 1] == times[j] or times[j + 2] == times[j + 1]:
            change[j] = True
    for i in range(rows):
        for j in range(nt - 2):
            if change[j]:
                continue
            a = values[i, j]
            b = values[i, j + 1]
            c = values[i, j + 2]
            lam = (times[j + 1] - times[j]) / (times[j + 2] - times[j])
            chord = a + lam * (c - a)
            if abs(b - chord) > 4e-16 * max(abs(a), abs(b), abs(c)):
                change[j] = True


def _samples(t, arr, n, label) -> Drive:
    """Constant, per-scenario constants or samples over ``t``, as a drive."""
    nt = len(t)
    if arr.ndim == 0:
        return _constant(arr, label)
    if n is None:
        if arr.shape == (nt,):
            return _corners(t, arr, label)
        raise ParameterError(
            f"{label} for a scalar u0 must be a number or have shape ({nt},) like t, got "
            f"shape {arr.shape}"
        )
    if arr.shape == (n,):
        if n == nt and nt > 1:
            # as many scenarios as output times: constants or samples? say which
            raise ParameterError(
                f"{label} of shape ({n},) is ambiguous with {n} scenarios and {nt} output "
                f"times: give one constant per scenario as shape ({n}, 1) "
                f"({label}[:, None]), or samples over t shared by all as shape (1, {nt}) "
                f"({label}[None, :])"
            )
        return _constant(arr, label)
    if arr.shape == (n, 1) and nt != 1:
        return _constant(arr[:, 0], label)
    if arr.ndim == 2 and arr.shape[1] == nt and arr.shape[0] in (1, n):
        return _corners(t, arr, label)
    raise ParameterError(
        f"{label} for u0 of shape ({n},) must be a number, shape ({n},) or ({n}, 1) for one "
        f"constant per scenario, or ({n}, {nt}) (or (1, {nt}) for one programme shared by "
        f"all), got shape {arr.shape}"
    )


def _from_programme(prog: Programme, n, label) -> Drive:
    values = np.atleast_2d(prog.values)
    if values.shape[0] not in (1,) + (() if n is None else (n,)):
        raise ParameterError(
            f"{label} Programme has {values.shape[0]} rows; give one row, or one per "
            f"scenario ({n if n is not None else 1})"
        )
    return _corners(prog.times, values, label)


def _zero_crossings(times, values) -> np.ndarray:
    """Times [s] where a piecewise-linear programme passes through zero inside a segment."""
    if times.size < 2:
        return np.zeros(0)
    a, b = values[:, :-1], values[:, 1:]
    cross = (a * b < 0) & (np.diff(times) > 0)
    rows, k = np.nonzero(cross)
    lam = a[rows, k] / (a[rows, k] - b[rows, k])
    return np.unique(times[k] + lam * (times[k + 1] - times[k]))


def _is_njit(f) -> bool:
    return isinstance(f, numba.core.registry.CPUDispatcher)


#: Each law's callback, built once: a control loop that simulates with the same law
#: again must not compile it again. Entries live as long as the process, as numba's own
#: compiled specialisations do (a callback refers to its law, so weak keys would not
#: free them either).
_CALLBACKS: dict = {}


def first_class_law(law):
    """The engine's handle on a ``numba.njit`` law ``f(t, u)`` [N]: a C callback.

    The engine's kernels take every such callback as one first-class function type
    ``float64(float64, float64)``, so they are compiled once and cached across
    processes; only the law itself (a fraction of a second) is compiled for a new law.
    Passing the dispatcher instead compiles the whole engine anew for each law (seconds).
    An exception raised inside the law becomes NaN, which the engine reports as a
    non-finite force naming the law and the time (a callback cannot raise).

    Parameters
    ----------
    law : numba dispatcher
        The user's ``numba.njit`` function ``f(t [s], u [m/s]) -> thrust [N]``.

    Returns
    -------
    numba cfunc or dispatcher
        The callback, or ``law`` itself when it does not compile with that signature
        (the engine then specialises on it, as before).
    """
    callback = _CALLBACKS.get(law)
    if callback is not None:
        return callback

    def guarded(t, u):
        try:
            return law(t, u)
        except Exception:  # a callback cannot raise: the engine reports the NaN
            return np.nan

    try:
        callback = numba.cfunc(LAW_SIGNATURE)(guarded)
    except Exception:  # any typing failure: the engine specialises on the dispatcher
        callback = law
    _CALLBACKS[law] = callback
    return callback


def _same_blend(a, b) -> bool:
    """Whether two models blend the same nominal line (the feedforward's ``R_nom``)."""
    if a is b:
        return True
    ta, tb = a.table, b.table
    return (ta.data.shape == tb.data.shape and np.array_equal(ta.data, tb.data)
            and np.array_equal(ta.index, tb.index))


def _feedback_drive(model, law: SpeedFeedback, t, n) -> Drive:
    if not _same_blend(law.model, model):
        # the engine's feedforward is the simulated model's R_nom; the law's is its own
        # model's (a law designed on the clean hull, run on a fouled one): its own code
        drive = python_drive(law, n, f"SpeedFeedback designed on another model "
                                     f"({law.model.name!r}, whose R_nom is its feedforward)")
        if isinstance(law.reference, Programme):  # steps end at its corners and jumps
            corners = _from_programme(law.reference, n, "SpeedFeedback reference").stops
            drive = dataclasses.replace(drive, stops=corners)
        return drive
    lo, hi = -math.inf, math.inf
    limits = law.thrust_limits
    params = None
    if type(limits) is PropellerLimits and engine_computes_its_thrust(limits.propeller):
        # compiled: the propeller's net thrust at -n_max and +n_max at each speed
        # (simulate.run_lines refuses limits that cross at the speeds the law sees)
        prop = limits.propeller
        params = np.array([law.gain, lo, hi, prop.max_shaft_speed, *prop.kernel_params])
    elif limits is not None:
        if callable(limits):
            return python_drive(law, n, "SpeedFeedback with thrust_limits a function of "
                                        "speed (constant limits and PropellerLimits run "
                                        "compiled, constant ones with a proved margin)")
        lo, hi = limits
    if params is None:
        params = np.array([law.gain, lo, hi])
    ref = law.reference
    if isinstance(ref, Programme):
        model.check_speed(ref.values, "SpeedFeedback reference")
        base = _from_programme(ref, n, "SpeedFeedback reference")
    elif callable(ref):
        return python_drive(law, n, "SpeedFeedback with a callable reference (a constant "
                                    "or a Programme runs compiled, with a proved margin)")
    else:
        base = _constant(ref, "SpeedFeedback reference")
    return Drive(FORCE_FEEDBACK, base.times, base.values, params, stops=base.stops,
                 law=law, label="SpeedFeedback")


def python_drive(f, n, label, name_of=None, shaft_law=False) -> Drive:
    """The drive of a Python callable ``f(t [s], u [m/s]) -> force [N]``.

    ``n`` is the number of scenarios, or None for a scalar run: ``f`` is then called
    with one float time and speed at a time. ``label`` names what the user gave in
    messages (``"thrust callable"``); messages name the callable ``name_of`` (default
    ``f``; give the user's own when ``f`` wraps it). ``shaft_law`` marks ``f`` as a
    shaft-speed callable's propeller thrust (:attr:`Drive.shaft_law`).
    """
    return Drive(FORCE_PROGRAMME, np.zeros(1), np.zeros((1, 1)), python=f,
                 scalar=n is None, label=label,
                 name=callable_name(f if name_of is None else name_of),
                 shaft_law=shaft_law)


#: The label of the drive of a shaft-speed callable: the propeller runs in Python.
SHAFT_SPEED_CALLABLE = "shaft-speed callable"


def check_callable_shaft_speed(drive: Drive, uncertainty) -> None:
    """Refuse a shaft-speed callable under wake-fraction, thrust-deduction or current
    intervals (the model's or the run's, a known current among them).

    The callable's propeller thrust is computed in Python from the line's speed, where
    the engine's worst cases of these intervals, and the current's inflow ``u - c``, do
    not reach: its bounds would miss members of the family (a review found the exact
    speed of the wake 0.15, deduction 0.20 member 0.33 m/s below the lower bound).

    Raises
    ------
    ParameterError
        Saying which intervals and what to give instead.
    """
    if not drive.shaft_law or uncertainty is None:
        return
    acting = [name.replace("_", " ") for name in ("wake_fraction", "thrust_deduction", "current")
              if getattr(uncertainty, name) is not None]
    if acting:
        raise ParameterError(
            f"{drive.label} {drive.name}: with a {' and a '.join(acting)} (the model's "
            "uncertainty, params= or current=), a shaft speed given as a callable runs the "
            "propeller in Python, where the engine's worst cases of them do not reach, so "
            "its bounds would miss members of the family. Give the shaft speed as a "
            "constant, samples over t or a Programme (compiled, with these intervals); for "
            "shaft-speed feedback on the family, step it in your own loop with "
            "fuzzyship.envs.step_speeds(model, speeds, shaft_speed, dt, "
            "action='shaft_speed'), which holds each command over dt with the intervals")


#: Speeds of the probe of :func:`check_stateless` in floats, across the range [-]: a
#: law of high gain leaves its saturation only near its reference, which some of them
#: must reach.
PROBE_SPEEDS = 48


def check_stateless(drive: Drive, t0: float, t1: float, u0, speed_range,
                    of_time: bool = False) -> None:
    """Refuse a Python callable whose force at one ``(t, u)`` changes with the calls
    made in between: a closure that integrates the speed error, counts its calls or
    draws random numbers.

    The engine calls a callable at every stage of every step, for the three lines, and
    not in time order (a rejected step is retried from its start), so a callable with
    state gives a plausible, wrong speed, and bounds that bound nothing. The probe calls
    it in a sequence, then in the same sequence again, and compares the forces to a
    relative 1e-9 (a law that solves for its value iteratively differs in its last
    bits). The calls are made as the engine makes them, with floats in a scalar run
    (or for a law that refuses arrays) and with arrays of one value per scenario in a
    batch run:

    * for a batch run, three calls: the start speeds, then speeds across the range,
      then the same reversed;
    * the first start speed and :data:`PROBE_SPEEDS` speeds across the range, in a
      scrambled order, each call at one speed (a law of high gain is saturated away
      from its reference, and hides its state there);
    * as many speeds at times across the whole run, in a scrambled order (a controller
      sampled once per period holds its value between samples).

    The first two sequences' times lie just after the run's start (not at it, where a
    law may reset itself; close together, so that an integrator's state stays small)
    and go forward, then back. A call that raises, or returns no number, leaves its
    pair out: the run reports it in context.

    It is a check, not a proof: a state that moves no force it samples (a controller
    that holds its output for some milliseconds of wall time) passes.

    Parameters
    ----------
    drive : Drive
        With ``drive.python`` the callable (nothing is checked for other drives).
    t0, t1 : float
        The run's first and last times [s].
    u0 : ndarray
        The scenarios' start speeds [m/s] (not changed: the callable gets copies).
    speed_range : (float, float)
        The model's range [m/s], where the other calls' speeds lie.
    of_time : bool
        ``drive.python`` wraps a thrust ``T(t)`` of time alone (the bounds of
        :mod:`fuzzyship.bounds`): the message speaks of ``t``, not ``(t, u)``.

    Raises
    ------
    ParameterError
        Naming the callable, the two forces and the call, and what to do instead.
    """
    f = drive.python
    if f is None or not np.size(u0):
        return
    lo, hi = (float(x) for x in speed_range)
    start_speeds = np.array(u0, dtype=float).ravel()
    n = start_speeds.size
    step = 1e-3 * (t1 - t0)
    golden = np.mod(np.arange(1, PROBE_SPEEDS + 1) * 0.6180339887498949, 1.0)
    speeds = [float(start_speeds[0]), *(lo + (hi - lo) * golden)]
    times = t0 + step * (1.0 + np.arange(len(speeds)) / len(speeds))
    # and across the whole run: a controller sampled once per period holds its value
    # between samples, and only a call of a later period changes what it gives earlier
    wide = t0 + (t1 - t0) * golden
    across = np.mod(np.arange(1, PROBE_SPEEDS + 1) * 0.4142135623730950, 1.0)
    floats = [(float(tt), uu) for tt, uu in zip(times, speeds, strict=True)]
    spread_in_time = [(float(tt), float(lo + (hi - lo) * a))
                      for tt, a in zip(wide, across, strict=True)]
    if drive.scalar:
        sequences = [(floats, False), (spread_in_time, False)]
    else:  # arrays of one value per scenario, as the engine calls a batch law
        spread = np.linspace(lo, hi, n) if n > 1 else np.array([lo + 0.6 * (hi - lo)])
        # unequal steps and speeds: an integrator's change over the closed cycle of
        # times, sum (r - u_j) dt_j, must not cancel
        three = [(np.full(n, t0 + 2.0 * step), start_speeds),
                 (np.full(n, t0 + 3.5 * step), spread),
                 (np.full(n, t0 + step), spread[::-1].copy())]
        sequences = [(three, True)] + [([(np.full(n, tt), np.full(n, uu)) for tt, uu in seq],
                                        True) for seq in (floats, spread_in_time)]
    while sequences:
        calls, arrays = sequences.pop(0)
        forces = _probe(f, calls * 2, arrays)
        if forces is None:  # a law of one time at a time: called with floats, so probed
            sequences = [(floats, False), (spread_in_time, False)]
            continue
        found = _first_change(forces, len(calls))
        if found is not None:
            j, k = found
            given = np.ravel(calls[j][1])  # one speed per element, or one for all
            tt, uu = float(np.ravel(calls[j][0])[0]), float(given[k % given.size])
            before = float(np.ravel(forces[j])[k])
            after = float(np.ravel(forces[j + len(calls)])[k])
            break
    else:
        return
    if of_time:
        raise ParameterError(
            f"{drive.label} {drive.name} is not a function of t alone: it gave "
            f"{before!r} N at t = {tt!r} s, and {after!r} N at the same t {len(calls)} "
            "calls later. The engine calls the thrust at every stage of every integration "
            "step, and retries a rejected step from its start, so it must keep no state "
            "between calls (no call counter, no random draws). Give a random force as a "
            "function of its samples, e.g. lambda t: np.interp(t, times, samples)")
    shaft = drive.shaft_law
    loop = "model.step_shaft_speed" if shaft else "model.step"
    what = "net thrust through the propeller, from its shaft speed" if shaft else "thrust"
    raise ParameterError(
        f"{drive.label} {drive.name} is not a function of (t, u) alone: it gave a "
        f"{what} of {before!r} N at t = {tt!r} s, u = {uu!r} m/s, and {after!r} N at the "
        f"same t and u {len(calls)} calls later. The engine "
        "calls a law at every stage of every integration step, for the nominal and both "
        "bounds, and not in time order, so it must keep no state between calls (no "
        "integrator, no call counter, no random draws). Give a random force as samples "
        "over t; run a controller with state (a PI's integrator, a sampled controller) "
        f"in your own loop over {loop}, keeping the state in the loop, or close it with "
        "python-control (fuzzyship.control.controller_nlsys)")


def _first_change(forces, m):
    """``(call, element)`` of the first force of the second pass of ``m`` calls that
    differs from the first pass's (to a relative 1e-9), or None."""
    # a law's NaN or inf at one probe speed is the run's to report, not the scale's
    finite = [np.abs(v[np.isfinite(v)]) for v in forces if v is not None]
    scale = max((float(np.max(a)) for a in finite if a.size), default=0.0)
    for j in range(m):
        first, again = forces[j], forces[j + m]
        if first is None or again is None:
            continue
        first, again = np.ravel(first), np.ravel(again)
        if first.shape != again.shape:  # a state that changed the shape of its value
            return j, 0
        same = np.isclose(first, again, rtol=1e-9, atol=1e-12 * scale, equal_nan=True)
        if not np.all(same):
            return j, int(np.flatnonzero(~same)[0])
    return None


def _probe(f, calls, arrays: bool):
    """The forces of ``f`` at ``calls`` as float arrays (None for a call that raised or
    returned no number), or None for all when ``arrays`` and the first call raises a
    TypeError or ValueError (a law of one time at a time)."""
    out = []
    with np.errstate(all="ignore"):
        for i, (tt, uu) in enumerate(calls):
            args = (tt.copy(), uu.copy()) if arrays else (tt, uu)
            try:
                value = np.array(f(*args), dtype=float)  # a copy: a reused buffer stays
            except (TypeError, ValueError):
                if arrays and i == 0:
                    return None
                out.append(None)
                continue
            except Exception:  # the user's code: the run reports it in context
                out.append(None)
                continue
            out.append(value)
    return out


def rpm_as_shaft_speed(rpm):
    """A shaft-speed input given in rev/min, as the same input in rev/s.

    Parameters
    ----------
    rpm : float, array_like, Programme or callable
        Shaft speed [rev/min] in any form ``shaft_speed=`` takes: a number, one per
        scenario, samples over ``t``, a :class:`Programme`, a callable ``t -> rpm`` (or
        ``(t, u) -> rpm``) or
        a ``dask.array``.

    Returns
    -------
    float, ndarray, Programme or callable
        The same input divided by 60 [rev/s], by
        :func:`~fuzzyship.propulsion.rpm_to_rev_per_s` (a dask array lazily).
    """
    if rpm is None:
        return None
    if isinstance(rpm, Programme):
        return Programme(rpm.times, rpm_to_rev_per_s(rpm.values))
    if callable(rpm):
        def shaft_speed(*args):  # t, or (t, u) for a feedback law
            return rpm_to_rev_per_s(np.asarray(rpm(*args)))

        shaft_speed.__name__ = getattr(rpm, "__name__", type(rpm).__name__)
        shaft_speed.__wrapped__ = rpm  # its signature, for propulsion.takes_speed
        return shaft_speed
    if hasattr(rpm, "__dask_graph__"):  # a lazy array stays lazy
        return rpm / rev_per_s_to_rpm(1.0)
    try:
        complex_ = np.iscomplexobj(rpm)
    except ValueError:  # ragged
        complex_ = False
    if complex_:
        raise ParameterError(f"rpm must be real, got a complex value ({rpm!r})")
    return rpm_to_rev_per_s(rpm)


def shaft_speed_argument(shaft_speed, rpm):
    """The shaft-speed input [rev/s] from ``shaft_speed=`` or the deprecated ``rpm=``.

    Parameters
    ----------
    shaft_speed : float, array_like, Programme or callable or None
        Shaft speed [rev/s], returned as it is.
    rpm : float, array_like, Programme or callable or None
        The deprecated spelling [rev/min]: converted by :func:`rpm_as_shaft_speed`, with
        a :class:`~fuzzyship.errors.DeprecatedSpellingWarning`.

    Returns
    -------
    float, ndarray, Programme, callable or None
        The shaft speed [rev/s], None when neither is given.

    Raises
    ------
    ParameterError
        If both are given.
    """
    if rpm is None:
        return shaft_speed
    if shaft_speed is not None:
        raise ParameterError("give shaft_speed [rev/s] or the deprecated rpm [rev/min], not "
                             "both")
    warn_deprecated(RPM_DEPRECATED)
    return rpm_as_shaft_speed(rpm)


def as_drive(model, thrust, shaft_speed, t, n) -> Drive:
    """The drive for ``simulate(model, thrust, t, u0, shaft_speed=shaft_speed)``.

    Parameters
    ----------
    model : SurgeModel
    thrust, shaft_speed : see :func:`fuzzyship.simulate`
        Exactly one is given: net thrust [N] or shaft speed [rev/s].
    t : ndarray
        Output times [s].
    n : int or None
        Number of scenarios, or None for a scalar ``u0``.
    """
    if shaft_speed is not None:
        if thrust is not None:
            raise ParameterError("give either thrust [N] or shaft_speed [rev/s], not both")
        prop = model.propeller
        if prop is None:
            raise ParameterError(
                f"model {model.name!r} has no propeller, so it cannot take a shaft speed "
                "(shaft_speed)"
            )
        # the engine would run the plain open-water formula, not this object's thrust
        require_plain_propeller(
            prop, "the engine", "Use a plain Propeller with the parameters that give its "
            "thrust, or, in simulate and monte_carlo, give the thrust as a callable, "
            "thrust=lambda t, u: propeller.net_thrust(u, n(t)), which runs its code (with "
            "an estimated margin)")
        if callable(shaft_speed) and not isinstance(shaft_speed, Programme):
            return python_drive(prop.thrust_function(shaft_speed), n, SHAFT_SPEED_CALLABLE,
                                name_of=shaft_speed, shaft_law=True)
        if isinstance(shaft_speed, Programme):
            base = _from_programme(shaft_speed, n, "shaft_speed")
        else:
            base = _samples(t, check_finite("shaft_speed", shaft_speed), n, "shaft_speed")
        within_max_shaft_speed(base.values, prop.max_shaft_speed,
                               "shaft-speed programme: shaft speed")
        # the thrust has a kink where the shaft speed passes zero (|n| terms): a step
        # ends there too
        stops = np.union1d(base.stops, _zero_crossings(base.times, base.values))
        return Drive(FORCE_PROPELLER, base.times, base.values, prop.kernel_params,
                     stops=stops, label="shaft speed")
    if thrust is None:
        raise ParameterError("give thrust [N] (constant, array over t, Programme or callable "
                             "f(t, u)) or shaft_speed [rev/s]")
    if isinstance(thrust, Programme):
        return _from_programme(thrust, n, "thrust")
    if isinstance(thrust, SpeedFeedback):
        return _feedback_drive(model, thrust, t, n)
    if isinstance(thrust, ScheduledPI):
        raise ParameterError(
            "a ScheduledPI has an integrator state, and simulate takes static laws only "
            "(SpeedFeedback, a numba.njit or Python f(t, u)): its bounds would need the "
            "comparison principle, which a PI's two-state loop does not satisfy. Close its "
            "loop with python-control: fuzzyship.control.controller_nlsys(pi) with "
            "fuzzyship.control.to_nlsys(model) (nominal, no guaranteed bounds)"
        )
    if _is_njit(thrust):
        return Drive(FORCE_NJIT, np.zeros(1), np.zeros((1, 1)),
                     user=first_class_law(thrust), law=thrust,
                     label="njit thrust function", name=callable_name(thrust))
    if callable(thrust):
        return python_drive(thrust, n, "thrust callable")
    return _samples(t, check_finite("thrust", thrust), n, "thrust")


def callable_name(f) -> str:
    """How messages name a user's callable: its quoted ``__name__`` (or its type's)."""
    return repr(getattr(f, "__name__", type(f).__name__))


def evaluate(drive: Drive, model, t: float, u: np.ndarray, within: float | None = None, *,
             propeller=None, current=0.0):
    """The drive's force [N] at time ``t`` [s] and speeds ``u`` ``(n,)`` [m/s], in numpy.

    For the exact references, which solve the non-linear ODE independently of the
    engine. The programme's segment is the one in force at time ``within`` (default
    ``t``; at a corner the right-hand one), so a solver restarted at every corner can
    ask for the one-sided values of the piece it integrates. ``propeller`` replaces the
    model's (another wake fraction or thrust deduction), and its inflow is ``u - current``.
    """
    u = np.asarray(u, dtype=float)
    if drive.python is not None:
        if drive.scalar:
            return np.array([float(np.asarray(drive.python(t, float(x)))) for x in u])
        return np.broadcast_to(np.asarray(drive.python(t, u), dtype=float), u.shape)
    if drive.kind == FORCE_NJIT:
        return np.array([drive.law(float(t), float(x)) for x in u])
    times, values = drive.times, drive.values
    if times.size == 1:
        p = values[:, 0]
    else:
        at = t if within is None else within
        k = int(np.clip(np.searchsorted(times, at, side="right") - 1, 0, times.size - 2))
        t0, t1 = times[k], times[k + 1]
        lam = 1.0 if t1 == t0 else min(max((t - t0) / (t1 - t0), 0.0), 1.0)
        a, b = values[:, k], values[:, k + 1]
        p = np.clip(a + lam * (b - a), np.minimum(a, b), np.maximum(a, b))
    p = np.broadcast_to(p, u.shape)
    if drive.kind == FORCE_PROGRAMME:
        return np.array(p)
    if drive.kind == FORCE_PROPELLER:
        prop = model.propeller if propeller is None else propeller
        return prop.net_thrust(u - current, p)
    gain, lo, hi = drive.params[:FEEDBACK_PARAMS]
    if drive.params.size > FEEDBACK_PARAMS:  # PropellerLimits, in numpy: its own
        low, high = drive.law.thrust_limits(u)
        # ordered as the engine orders them (crossed only beyond the speeds checked)
        lo, hi = np.minimum(low, high), np.maximum(low, high)
    return np.clip(model.thrust_for_speed(p) + gain * (p - u), lo, hi)
