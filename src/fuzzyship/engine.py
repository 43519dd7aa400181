"""The one integrator: compiled adaptive Dormand-Prince 5(4) for ``m du/dt = F - R_line(u)``.

Every trajectory of the Takagi-Sugeno model goes through this module:
:func:`fuzzyship.simulate` (nominal, lower and upper, one or many scenarios),
:meth:`SurgeModel.step`, the tuner and the paper's linear bounding solutions for a
callable thrust (:mod:`fuzzyship.bounds`, on one-rule tables). (The exact references
that check it, and the trial fit, use ``solve_ivp``.)
``docs/engine.md`` describes the method; in short:

* **One clock per trajectory.** Each (line, scenario) pair is an independent scalar
  ODE with its own adaptive step (Hairer, Norsett & Wanner's Dormand-Prince 5(4) with
  Shampine's continuous extension, as scipy's RK45). Batches run in parallel
  (``numba.prange`` over scenarios) and agree exactly with the same scenarios run
  one by one.
* **Steps end at kinks.** A step never straddles a corner of the force programme (it
  is cut to end there; a repeated time is a jump, and the step on each side sees its
  own one-sided values), and is cut to end just past a kink speed of the blend (rule
  nodes, membership corners), where the right-hand side loses smoothness.
* **Forces** (:data:`FORCE_KINDS`): a programme of time (constant or piecewise
  linear), a propeller at a shaft-speed programme, the built-in speed feedback, or a
  ``numba.njit`` function ``f(t, u)`` — all inside the compiled loop. A Python
  callable is served by :func:`integrate_lockstep`, which advances all trajectories
  one step at a time (each still on its own clock) and calls it once per stage and
  line for all scenarios.
* **Margins.** Under a thrust programme, a propeller at a shaft-speed programme (``K_T``
  of degree <= 2) or the built-in speed feedback with constant limits, each bound's
  margin is *proved*
  (``docs/margin.md``): the defect of the continuous extension is bounded over every
  step by exact polynomial algebra on the blend's rational pieces and accumulated as a
  sub-/super-solution (:func:`_step_defect`). Otherwise, and for the nominal, the
  absolute embedded error estimates are accumulated along each trajectory, plus, at an
  output between step ends, the distance between the continuous extension and a cubic
  Hermite interpolant (an order lower), times ``safety``. Both bounds of a scenario are
  widened outward by the larger of their two margins.
* **Declared stops, capped steps, chattering.** Steps end at programme corners and at
  declared breakpoints, where a user force is evaluated one-sided; none is longer than
  ``max_step``; a force that chatters on a switching speed is stopped (status 3).
* **Exits held, not extrapolated** (``hold``, as :func:`fuzzyship.simulate` runs it): a
  trajectory that leaves its range is cut where it crosses, held at that end while its
  rate there points outward, and released when the rate turns inward (found at
  programme corners, and by sampling and bisection of the rate at the end).
* **Outputs you don't pay for.** ``OUT_ALL`` writes every output time, ``OUT_SUMMARY``
  only tracks the final value, minimum and maximum, ``OUT_FINAL`` only the final
  value; the last two use O(1) memory per trajectory.

The kernels report problems as status codes (:data:`STATUS`); the Python layer in
:mod:`fuzzyship.simulate` turns them into exceptions with messages.
"""

from __future__ import annotations

import weakref

import numba
import numba.extending
import numpy as np

from .blend import WIDENING, blend_value
from .propulsion import net_thrust_kernel, open_water_kernel

__all__ = [
    "FORCE_KINDS", "FORCE_PROGRAMME", "FORCE_PROPELLER", "FORCE_FEEDBACK", "FORCE_NJIT",
    "OUT_ALL", "OUT_SUMMARY", "OUT_FINAL", "STATUS", "RESULT_FIELDS",
    "RTOL", "ATOL", "STEP_RATE", "first_trial_step", "MARGIN_SAFETY", "MAX_STEPS",
    "integrate_batch", "integrate_serial", "PARALLEL_BATCH_MIN", "integrate_lockstep",
    "step_one", "step_shaft_one", "one_step", "one_shaft_step",
    "step_many", "step_many_parallel", "PARALLEL_STEP_MIN", "no_user_force",
    "PROVED_FORCES", "FEEDBACK_PARAMS",
    "CHATTER_STEPS", "SETTLE_STEPS",
    "outward", "MAX_CUTS", "LAW_SIGNATURE", "PROOF_RETRIES", "compiled_for",
]

#: Relative and absolute (per m/s of the range) error tolerances of the integrator.
RTOL = 1e-9
ATOL = 1e-12

#: Largest ``h * a_max / m`` of the first integration step.
STEP_RATE = 0.1


def first_trial_step(mass: float, max_slope: float) -> float:
    """The first trial step [s], ``STEP_RATE * mass / max_slope``: a tenth of the time
    constant of the fastest line (``mass`` [kg], ``max_slope`` [N s/m])."""
    return STEP_RATE * mass / max_slope


#: Factor on the accumulated error estimates that widen the bounds.
MARGIN_SAFETY = 10.0

#: Most integration steps one trajectory may take before it is refused.
MAX_STEPS = 200_000

#: Times one trajectory may retry a step the proof does not cover, at half its length,
#: before its margin falls back to the error estimate (:func:`_trajectory`).
PROOF_RETRIES = 8

#: Steps after which :func:`step_one` checks whether the speed has settled.
SETTLE_STEPS = 2_000

#: Elements from which :meth:`SurgeModel.step` uses :func:`step_many_parallel`, and
#: trajectories from which each of :func:`integrate_lockstep`'s kernel calls runs in
#: parallel (both: where two threads pay for starting them).
PARALLEL_STEP_MIN = 256

#: Scenarios [-] from which a run integrates them in parallel (:func:`integrate_batch`),
#: below which on one thread (:func:`integrate_serial`): a trajectory of three lines
#: takes about 0.1 ms, so 16 of them cost under 2 ms on one thread.
PARALLEL_BATCH_MIN = 16

# -- what drives a trajectory -------------------------------------------------------

#: Force kinds: ``F = p(t)``; ``F = T_net(u, n = p(t))``; ``F = sat(R_nom(r) + K (r - u))``
#: with ``r = p(t)``; ``F = f(t, u)`` for a compiled user function ``f``.
FORCE_PROGRAMME, FORCE_PROPELLER, FORCE_FEEDBACK, FORCE_NJIT = 0, 1, 2, 3
FORCE_KINDS = ("programme", "propeller", "feedback", "njit")

#: Force kinds whose bounds' numerical margin is proved (docs/margin.md): a programme, a
#: propeller whose K_T has degree <= 2 and the feedback law with a gain >= 0 and
#: constant limits (:func:`_provable`); for the others it is the error estimate.
PROVED_FORCES = (FORCE_PROGRAMME, FORCE_PROPELLER, FORCE_FEEDBACK)

#: Length of the built-in feedback's parameters ``(gain, low, high)`` with constant
#: limits; longer, they carry a propeller's (``n_max`` and its kernel parameters).
FEEDBACK_PARAMS = 3

#: Fields of a line's parameter row (``unc[..., line, :]``), the worst case of the
#: uncertainty for that line (``docs/uncertainty.md``): the current shifting the speed
#: at which R acts [m/s]; the factors on R where the line is >= 0 and < 0 [-]; the extra
#: force [N]; the masses [kg] dividing a net force >= 0 and < 0; and for a propeller,
#: whether to take the smallest (-1), largest (+1) or the one (0) open-water thrust over
#: the ranges ``1 - w`` in [W1, W2] and current in [C1, C2], and ``1 - t`` for a
#: thrust >= 0 and < 0.
U_SHIFT, U_KPOS, U_KNEG, U_FORCE, U_MPOS, U_MNEG = 0, 1, 2, 3, 4, 5
U_SEL, U_W1, U_W2, U_C1, U_C2, U_TPOS, U_TNEG = 6, 7, 8, 9, 10, 11, 12
U_FIELDS = 13

#: Output modes.
OUT_ALL, OUT_SUMMARY, OUT_FINAL = 0, 1, 2

#: Kernel status codes.
STATUS = {0: "ok", 1: "too many steps", 2: "non-finite force or speed", 3: "chattering"}

#: Steps shorter than the horizon over :data:`MAX_STEPS` whose stages see the force
#: flip sign, after which a trajectory is stopped as chattering (a force that switches
#: on a speed threshold: the solution slides along it), when they come within as many
#: times that step of time (a pace at which the run could not finish anyway). Longer
#: steps between them do not restart the count: on a bang-bang law's weak side, steps
#: grow long between its slides (measured: 18 s to the step budget before).
CHATTER_STEPS = 500

#: A stage rate counts towards a flip when its size exceeds this fraction of the
#: model's rate scale ``max_slope * max(1, |lo|, |hi|) / m`` [-]: far above rounding
#: noise at an equilibrium, far below a switching force.
CHATTER_RATE = 1e-6

#: Per-trajectory scalars the kernels return, in this order along the last axis: the
#: final, smallest and largest value of the *unwidened* line, the largest numerical
#: margin over the run, the first exit (time [s] and speed [m/s]; inf if none), the
#: status code, the number of accepted and rejected steps, where a failed run
#: stopped (time [s] and speed [m/s]; inf and 0 if it did not fail), 1 when the
#: line's margin is proved over the whole run (docs/margin.md), else 0, and the number
#: of steps the proof did not cover that were retried at half length (at most
#: :data:`PROOF_RETRIES`; 0 where nothing is proved).
RESULT_FIELDS = ("final", "max_margin", "minimum", "maximum", "exit_time", "exit_speed",
                 "status", "steps", "fail_time", "fail_speed", "proved", "retries")
_NRES = len(RESULT_FIELDS)

# -- Dormand-Prince 5(4) (Hairer, Norsett & Wanner, Table 5.2) ------------------------

_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = np.array([
    [0, 0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0],
    [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
])
# 5th minus 4th order weights: the embedded error estimate is h * sum E_i k_i
_E = np.array([35 / 384 - 5179 / 57600, 0.0, 500 / 1113 - 7571 / 16695,
               125 / 192 - 393 / 640, -2187 / 6784 + 92097 / 339200, 11 / 84 - 187 / 2100,
               -1 / 40])
# Shampine's continuous extension: u(t0 + x h) = u0 + h sum_i k_i (P[i] . [x, x^2, x^3, x^4])
_P = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
])


#: The signature of a compiled force law ``f(t [s], u [m/s]) -> [N]`` as the kernels
#: take it (:func:`fuzzyship.programme.first_class_law`).
LAW_SIGNATURE = numba.float64(numba.float64, numba.float64)


#: What fills the user-function slot when the force is built in. ``None``, not a
#: callback of :data:`LAW_SIGNATURE`: a callback argument costs numba's dispatcher about
#: 25 us to type and unbox on every call, which :meth:`SurgeModel.step` cannot afford.
#: The kernels are therefore compiled once for ``None`` and once for callbacks.
no_user_force = None


def _call_user(user, t, u):  # pragma: no cover - replaced by the overload below
    raise NotImplementedError


@numba.extending.overload(_call_user, jit_options={"cache": True})
def _call_user_impl(user, t, u):
    if isinstance(user, numba.types.NoneType):
        return lambda user, t, u: 0.0
    return lambda user, t, u: user(t, u)


# -- programmes of time -----------------------------------------------------------------


@numba.njit(cache=True)
def _count_at_most(arr, x):
    """How many of the sorted ``arr`` are ``<= x`` (numpy's searchsorted 'right');
    a plain bisection compiles far faster than np.searchsorted."""
    a = 0
    z = arr.size
    while a < z:
        mid = (a + z) // 2
        if arr[mid] <= x:
            a = mid + 1
        else:
            z = mid
    return a


@numba.njit(cache=True)
def _count_below(arr, x):
    """How many of the sorted ``arr`` are ``< x`` (searchsorted 'left')."""
    a = 0
    z = arr.size
    while a < z:
        mid = (a + z) // 2
        if arr[mid] < x:
            a = mid + 1
        else:
            z = mid
    return a


@numba.njit(cache=True)
def _segment(times, t):
    """Segment of the piecewise-linear programme in force just after time ``t``:
    ``-1`` before the first corner, ``len - 1`` from the last on, else ``k`` with
    ``times[k] <= t < times[k + 1]`` (a repeated time is a jump: the later copy wins).
    """
    k = _count_at_most(times, t) - 1
    return k


@numba.njit(cache=True)
def _programme(times, values, row, seg, t):
    """Programme value at ``t`` on segment ``seg`` (one-sided at the segment's ends)."""
    if seg < 0:
        return values[row, 0]
    if seg >= times.size - 1:
        return values[row, times.size - 1]
    t0 = times[seg]
    t1 = times[seg + 1]
    a = values[row, seg]
    b = values[row, seg + 1]
    lam = (t - t0) / (t1 - t0)
    lam = min(max(lam, 0.0), 1.0)
    v = a + lam * (b - a)
    # never overshoot the two samples through rounding (e.g. past the highest rpm)
    return min(max(v, min(a, b)), max(a, b))


@numba.njit(cache=True)
def _segment_line(times, values, row, seg):
    """The programme on segment ``seg`` as ``(t0, a, slope, low, high)``: its value at
    ``t`` is :func:`_on_line`. Found once per segment, so that a stage costs no division."""
    if seg < 0:
        a = values[row, 0]
        return 0.0, a, 0.0, a, a
    if seg >= times.size - 1:
        a = values[row, times.size - 1]
        return 0.0, a, 0.0, a, a
    t0 = times[seg]
    a = values[row, seg]
    b = values[row, seg + 1]
    return t0, a, (b - a) / (times[seg + 1] - t0), min(a, b), max(a, b)


@numba.njit(cache=True)
def _on_line(line, t):
    """The programme's value at ``t`` on a :func:`_segment_line` (never past its ends)."""
    t0, a, slope, low, high = line
    return min(max(a + (t - t0) * slope, low), high)


@numba.njit(cache=True)
def _propeller(params, unc, u, n):
    """Net propeller thrust [N] at speed ``u`` and shaft speed ``n``, at the line's worst
    case over the wake fraction and the current (the inflow ``a = (1 - w)(u - c)/D``
    ranges over a box whose extremes are its corners; the thrust of a linear ``K_T`` is
    linear in ``a``)."""
    d = params[0]
    if unc[U_SEL] == 0.0:
        thrust = open_water_kernel(params, unc[U_W1] * (u - unc[U_C1]) / d, n)
    else:
        lo = np.inf
        hi = -np.inf
        for w in (unc[U_W1], unc[U_W2]):
            for c in (unc[U_C1], unc[U_C2]):
                a = w * (u - c) / d
                lo = min(lo, a)
                hi = max(hi, a)
        t1 = open_water_kernel(params, lo, n)
        t2 = open_water_kernel(params, hi, n)
        thrust = min(t1, t2) if unc[U_SEL] < 0 else max(t1, t2)
    return thrust * (unc[U_TPOS] if thrust >= 0.0 else unc[U_TNEG])


@numba.njit(cache=True)
def _force(kind, p, params, user, unc, t, u):
    """The force ``F(t, u)`` [N] of one trajectory (its line's worst case ``unc``) for
    ``kind`` FORCE_NJIT, a user's njit function, or FORCE_PROPELLER, a propeller at shaft
    speed ``p``, the programme's value at ``t`` (:func:`_rate` takes the other kinds'
    itself)."""
    if kind == FORCE_NJIT:
        return _call_user(user, t, u)
    return _propeller(params, unc, u, p)


@numba.njit(cache=True)
def _feedback(data, index, params, r, u, ff):
    """The built-in speed feedback's thrust [N] at reference ``r`` and speed ``u``:
    ``params = (gain, low, high)``, with +-inf for no limit. ``ff`` is the feedforward
    ``R_nom(r)`` [N] when the caller has it (a reference constant on the segment), else
    NaN.

    Its own function, called by :func:`_rate` itself: inlined into :func:`_force`, its
    blend evaluation made every other force's stage slower, and called through
    :func:`_force` it paid for passing seven arrays on every stage.
    """
    if ff != ff:
        ff = blend_value(data, index, 0, r, np.int64(0))[0]
    f = ff + params[0] * (r - u)
    low, high = _feedback_limits(params, u)
    return min(max(f, low), high)


@numba.njit(cache=True, inline="always")
def _feedback_limits(params, u):
    """The built-in speed feedback's thrust limits ``(low, high)`` [N] at speed ``u``:
    ``params[1:3]`` for constant ones; for a propeller's
    (:class:`~fuzzyship.controllers.PropellerLimits`, ``params = (gain, -inf, inf,
    n_max, *kernel_params)``, longer than :data:`FEEDBACK_PARAMS`) its net thrust at
    ``-n_max`` and ``+n_max``, ordered."""
    if params.size > FEEDBACK_PARAMS:
        prop = params[FEEDBACK_PARAMS + 1:]
        low = net_thrust_kernel(prop, u, -params[FEEDBACK_PARAMS])
        high = net_thrust_kernel(prop, u, params[FEEDBACK_PARAMS])
        # they cross only beyond the speeds the law sees (refused there by
        # simulate.run_lines): a trial stage far out, whose step is not kept
        return min(low, high), max(low, high)
    return params[1], params[2]


@numba.njit(cache=True)
def _feedforward(kind, data, index, on):
    """The built-in speed feedback's feedforward ``R_nom(r)`` [N] on a programme segment
    ``on`` (:func:`_segment_line`) whose reference ``r`` is constant, else NaN: found
    once per segment instead of on every stage, as :func:`_feedback` would (the same
    value, to the bit)."""
    if kind != FORCE_FEEDBACK or on[2] != 0.0:
        return np.nan
    return blend_value(data, index, 0, _on_line(on, on[0]), np.int64(0))[0]


@numba.njit(cache=True)
def _saturation_fraction(kind, times, values, row, seg, params, data, index, t0, u0,
                         t1, u1, ff):
    """Fraction of a step at which the built-in speed feedback enters or leaves its
    saturation, or its reference reaches a kink of the nominal line that gives its
    feedforward (kinks of the force in u and t), or 1 for none; as for blend kinks
    (:func:`_kink_fraction`), one in the last 1 % of the step, or within rounding of its
    start, is let through. ``ff`` is the segment's :func:`_feedforward` (NaN if the
    reference moves)."""
    if kind != FORCE_FEEDBACK:
        return 1.0
    r0 = _programme(times, values, row, seg, t0)
    r1 = _programme(times, values, row, seg, t1)
    # the reference is linear on the step: the fraction at which it reaches a kink
    theta = _kink_fraction(data[index[2]:index[2] + index[1]], r0, r1)
    low0, high0 = _feedback_limits(params, u0)
    low1, high1 = _feedback_limits(params, u1)
    if not (np.isfinite(low0) or np.isfinite(high0)):
        return theta
    if ff == ff:  # a constant reference: r0 = r1, its feedforward found already
        d0 = ff + params[0] * (r0 - u0)
        d1 = ff + params[0] * (r1 - u1)
    else:
        d0 = blend_value(data, index, 0, r0, np.int64(0))[0] + params[0] * (r0 - u0)
        d1 = blend_value(data, index, 0, r1, np.int64(0))[0] + params[0] * (r1 - u1)
    # the demand's distance to each limit at the step's ends (a propeller's limits move
    # with the speed): where it changes sign, linearly between them
    for limit0, limit1 in ((low0, low1), (high0, high1)):
        g0 = d0 - limit0
        g1 = d1 - limit1
        if np.isfinite(limit0) and g0 * g1 < 0.0:
            # (d0 - d1) first: for a constant limit, the same bits as (d0 - limit)/(d0 - d1)
            x = g0 / ((d0 - d1) - (limit0 - limit1))
            if x < 0.99 and abs(g0) > 1e-12 * max(1.0, abs(limit0)):
                theta = min(theta, x)
    return theta


@numba.njit(cache=True)
def _acceleration(unc, force, line_value):
    """``du/dt`` [m/s^2] from the force [N] and the line's resistance [N] at the line's
    worst case: the factor on R and the mass chosen by sign (``docs/uncertainty.md``)."""
    r = unc[U_KPOS] * line_value if line_value >= 0.0 else unc[U_KNEG] * line_value
    net = force - r + unc[U_FORCE]
    return net / unc[U_MPOS] if net >= 0.0 else net / unc[U_MNEG]


@numba.njit(cache=True, inline="always")
def _rate(kind, p, ff, params, user, data, index, line, unc, t, u, piece):
    """``(du/dt, piece)`` of one trajectory at ``(t, u)``, with the programme's value ``p``
    there (:func:`_force`); ``piece`` is the blend hint.

    Inlined, and a thrust programme's force taken here, not in :func:`_force`: this is
    the stage evaluation, and a call with its dozen array arguments cost more than the
    evaluation itself."""
    x, piece = blend_value(data, index, line, u - unc[U_SHIFT], piece)
    if kind == FORCE_PROGRAMME:
        f = p
    elif kind == FORCE_FEEDBACK:
        f = _feedback(data, index, params, p, u, ff)  # three arrays to pass, not seven
    else:
        f = _force(kind, p, params, user, unc, t, u)
    return _acceleration(unc, f, x), piece


# -- the shared step machinery ----------------------------------------------------------


@numba.njit(cache=True)
def _kink_fraction(kinks, u_old, u_new):
    """Fraction of a step at which it first reaches a kink speed, or 1 for none.

    A kink within the last 1 % of the step is let through: the straddled part is then
    negligible, and the embedded error estimate, which weighs the last stages most,
    sees it. One near the start is not: the estimate weighs the first stage 0.0012 and
    the solution 0.09, so the error there would go unseen (a run that let such steps
    through had 10 times the error at rtol 1e-9). Only a kink within rounding of the
    start (1e-12 of the speed) is let through, so that a step from a kink is not cut.
    """
    if kinks.size == 0 or u_new == u_old:
        return 1.0
    if u_new > u_old:
        i = _count_at_most(kinks, u_old)
        if i >= kinks.size:
            return 1.0
        kap = kinks[i]
    else:
        i = _count_below(kinks, u_old) - 1
        if i < 0:
            return 1.0
        kap = kinks[i]
    theta = (kap - u_old) / (u_new - u_old)
    if theta < 0.99 and abs(kap - u_old) > 1e-12 * max(1.0, abs(u_old)):
        return theta
    return 1.0


@numba.njit(cache=True)
def _reach_time(d, du, slope):
    """Time [s] to move the speed by ``d`` [m/s] (of the sign of ``du``), slightly past it.

    ``du`` is the rate [m/s^2] at the start and ``slope`` [1/s] the rate's change with
    speed along the last step (0 if unknown). With the rate linear in the speed, the
    speed moves exponentially and gets there at ``log1p(slope d / du) / slope``; the
    straight line ``d / du`` would overshoot an approach to equilibrium, land short and
    take another step. Where the linear rate vanishes first it is inf."""
    x = slope * d / du
    if abs(x) < 1e-8:
        return d / du * 1.001
    if x <= -1.0:
        return np.inf
    return np.log1p(x) / slope * 1.001


@numba.njit(cache=True)
def _reach_next_kink(kinks, u, du, slope):
    """Time [s] to the next kink ahead at rate ``du`` and ``slope``
    (:func:`_reach_time`), slightly past it; inf if none. A step that crosses one after
    all is cut there (:func:`_kink_fraction`)."""
    if kinks.size == 0 or du == 0.0:
        return np.inf
    if du > 0:
        i = _count_at_most(kinks, u)
        if i >= kinks.size:
            return np.inf
    else:
        i = _count_below(kinks, u) - 1
        if i < 0:
            return np.inf
    return _reach_time(kinks[i] - u, du, slope)


@numba.njit(cache=True)
def _reach_end(lo, hi, u, du, slope):
    """Time [s] to the end of the range ``[lo, hi]`` ahead at rate ``du`` and ``slope``
    (:func:`_reach_time`), slightly past it; inf if none. With ``simulate``'s hold a
    step that leaves is cut where it crosses (:func:`_crossing_fraction`); ending it
    near there keeps the extrapolated blend beyond the end out of its stages."""
    if du > 0.0 and u < hi:
        return _reach_time(hi - u, du, slope)
    if du < 0.0 and u > lo:
        return _reach_time(lo - u, du, slope)
    return np.inf


@numba.njit(cache=True)
def _new_step(h, ratio, cut):
    """Next step size from the error ratio (``<= 1`` accepts) and the kink cut."""
    if ratio == 0.0:
        factor = 5.0
    else:
        factor = min(5.0, max(0.2, 0.9 * ratio ** -0.2))
    if cut < 1.0:
        factor = min(factor, cut * 1.001)
    return h * factor


@numba.njit(cache=True)
def _lip_cap(lip, h_floor):
    """Longest next step [s] whose ``lip h`` the proof covers (0.6 of its 0.69), from the
    last step's one-sided Lipschitz rate ``lip`` [1/s]; inf where ``lip`` is 0, or where
    the cap would take more than a hundredth of the work limit (``h_floor`` is the
    horizon over ``max_steps``): the margin then falls back to the estimate instead."""
    if lip > 0.0 and 0.6 / lip >= 100.0 * h_floor:
        return 0.6 / lip
    return np.inf


@numba.njit(cache=True)
def _resumed_step(h, h_next, h_free):
    """Next step size after an accepted step ``h`` that a stop or a kink cut short of
    ``h_free``: at least ``h_free``, the largest size the error control asked for since
    its last rejection (at most ``max_step``, so a step capped there is not cut short).
    A short step's own error says little about the next (on a kink it straddles the
    kink), and growing from it, five times a step, cost four or five steps at every
    kink; the error control rejects a step too long."""
    return max(h_next, h_free) if h < h_free else h_next


@numba.njit(cache=True)
def _step_sizes(h, ratio, cut, h_free, max_step):
    """``(h_next, h_free)`` after a step ``h`` [s] with error ratio ``ratio`` and cut
    ``cut`` (:func:`_kink_fraction`): the next trial step, and the size the error
    control wants (:func:`_resumed_step`), updated by a rejection or an acceptance."""
    h_next = _new_step(h, ratio, cut)
    if ratio > 1.0:
        h_free = _new_step(h, ratio, 1.0)
    elif cut >= 1.0:  # accepted
        h_next = _resumed_step(h, h_next, h_free)
        h_free = min(h_next, max_step)  # a step capped at max_step is not cut short
    return h_next, h_free


@numba.njit(cache=True)
def _aimed_step(kinks, shift, hold, lo, hi, u_start, u, k_start, k_end, h_next):
    """The next trial step [s] after an accepted free step from ``u_start`` to ``u``
    [m/s] (rates ``k_start`` and ``k_end`` at its ends): ``h_next``, or shorter to end
    just past the next kink ahead and, with ``hold``, the range's end
    (:func:`_reach_next_kink`, :func:`_reach_end`, along the rate's slope over the
    step)."""
    slope = 0.0 if u == u_start else (k_end - k_start) / (u - u_start)
    reach = _reach_next_kink(kinks, u - shift, k_end, slope)
    if hold != 0:
        reach = min(reach, _reach_end(lo, hi, u, k_end, slope))
    return reach if 0.0 < reach < h_next else h_next


@numba.njit(cache=True)
def _dense_coefficients(u0, u1, h, ks, coef):
    """Per-step coefficients of the continuous extension ``u0 + h x (q1 + x (q2 + x (q3
    + x q4)))`` (``coef[0:4]``) and of the cubic Hermite interpolant through both ends
    ``h0 + x (h1 + x (h2 + x h3))`` (``coef[4:8]``), an order lower: their gap at an
    output bounds the extension's own error there."""
    for c in range(4):
        acc = 0.0
        for i in range(7):
            acc += ks[i] * _P[i, c]
        coef[c] = h * acc
    d0 = h * ks[0]
    d1 = h * ks[6]
    coef[4] = u0
    coef[5] = d0
    coef[6] = 3.0 * (u1 - u0) - 2.0 * d0 - d1
    coef[7] = 2.0 * (u0 - u1) + d0 + d1


@numba.njit(cache=True)
def _stage_speed(u, h, ks, stage):
    """Speed at which stage ``stage`` (1..6) evaluates the right-hand side."""
    v = u
    for j in range(stage):
        a = _A[stage, j]
        if a != 0.0:
            v += h * a * ks[j]
    return v


@numba.njit(cache=True)
def _error(h, ks):
    e = 0.0
    for i in range(7):
        e += _E[i] * ks[i]
    return abs(h * e)


@numba.njit(cache=True)
def _outputs(t_out, j, t_a, h, t_b, u0, u1, ks, acc, err, safety, widen, mode, out_row,
             marg_row, margin_op, res, lo, hi, tol, coef, base, est):
    """Write (or track) every output time in ``(t_a, t_b]``; return the next index.

    ``coef`` holds the step's :func:`_dense_coefficients`. The margin at an output is
    ``base + est * safety * (error estimate)``: ``base`` the proved margin at the step's
    end (docs/margin.md), ``est`` 1 to add the estimate (0 when the margin is proved).

    ``res`` holds the running minimum and maximum of the line, its largest margin
    (:func:`_track`) and its first exit: a widened bound outside ``[lo, hi]`` at an
    output is not guaranteed there.
    """
    nt = t_out.size
    if j >= nt or t_out[j] > t_b:
        return j
    # everything the loop reads is held in locals and the running extremes (as _track
    # keeps them) are stored once at the end: with a store to out_row per output, the
    # compiler cannot tell that coef and res are other arrays, and reloads them every
    # time (5x slower)
    inv_h = 1.0 / h
    c0, c1, c2, c3 = coef[0], coef[1], coef[2], coef[3]
    g0, g1, g2, g3 = coef[4], coef[5], coef[6], coef[7]
    fixed = acc + err
    scale = est * safety
    v_min, v_max, m_max, first_exit = res[2], res[3], res[1], res[4]
    store = mode == OUT_ALL
    store_margin = store and margin_op != 0
    while j < nt:
        tj = t_out[j]
        if tj > t_b:
            break
        if tj == t_b:
            value = u1
            e = fixed
        else:
            x = (tj - t_a) * inv_h
            value = u0 + x * (c0 + x * (c1 + x * (c2 + x * c3)))
            hermite = g0 + x * (g1 + x * (g2 + x * g3))
            e = fixed + abs(value - hermite)
        m = base + scale * e
        if store:
            out_row[j] = value
            if store_margin:
                marg_row[j] = m
        if value < v_min:
            v_min = value
        if value > v_max:
            v_max = value
        if m > m_max:
            m_max = m
        w = value + widen * m
        if (w < lo - tol or w > hi + tol) and tj < first_exit:
            first_exit = tj
            res[5] = w
        j += 1
    res[1] = m_max
    res[2] = v_min
    res[3] = v_max
    res[4] = first_exit
    return j


@numba.njit(cache=True)
def _interior_extrema(u0, u1, h, ks, coef, acc, err, safety, res, x_end, base, est):
    """Track an extremum of the continuous extension strictly inside a step.

    ``p(x) = u0 + x (c0 + x (c1 + x (c2 + x c3)))``: its derivative, a cubic, is scanned at
    nine points of ``[0, x_end]`` (``x_end`` < 1 for a step cut at a range end) and each
    sign change refined by bisection. At a root the value and its margin (with the
    Hermite gap, as at an output) enter the summary. ``coef`` holds the step's
    :func:`_dense_coefficients`.
    """
    c0, c1, c2, c3 = coef[0], coef[1], coef[2], coef[3]
    # the derivative's Bernstein coefficients on [0, x_end]: of one sign, it has no root
    d1 = 2.0 * c1 * x_end
    d2 = 3.0 * c2 * x_end * x_end
    d3 = 4.0 * c3 * x_end * x_end * x_end
    b1 = c0 + d1 / 3.0
    b2 = c0 + (2.0 / 3.0) * d1 + d2 / 3.0
    b3 = c0 + d1 + d2 + d3
    if min(c0, b1, b2, b3) > 0.0 or max(c0, b1, b2, b3) < 0.0:
        return
    prev_x = 0.0
    prev_d = c0
    checked = False
    for i in range(1, 9):
        x = i / 8.0 * x_end
        d = c0 + x * (2.0 * c1 + x * (3.0 * c2 + x * 4.0 * c3))
        if prev_d * d < 0.0:
            if not checked:
                # near an equilibrium the derivative's sign flips on most steps: bisect
                # only if an extremum could move the running extremes
                checked = True
                if _extrema_inside(u0, u1, coef, x_end, acc, err, safety, res, base, est):
                    return
            a, b, da = prev_x, x, prev_d
            for _ in range(40):
                mid = 0.5 * (a + b)
                dm = c0 + mid * (2.0 * c1 + mid * (3.0 * c2 + mid * 4.0 * c3))
                if da * dm <= 0.0:
                    b = mid
                else:
                    a, da = mid, dm
            xr = 0.5 * (a + b)
            value = u0 + xr * (c0 + xr * (c1 + xr * (c2 + xr * c3)))
            hermite = coef[4] + xr * (coef[5] + xr * (coef[6] + xr * coef[7]))
            _track(res, value, base + est * safety * (acc + err + abs(value - hermite)))
        prev_x = x
        prev_d = d


@numba.njit(cache=True)
def _bern4(a0, a1, a2, a3, a4):
    """``(min, max)`` of the Bernstein coefficients of the quartic ``sum a_i x^i`` on
    [0, 1] (:func:`_bern_range` for degree 4, without an array)."""
    b1 = a0 + 0.25 * a1
    b2 = a0 + 0.5 * a1 + a2 / 6.0
    b3 = a0 + 0.75 * a1 + 0.5 * a2 + 0.25 * a3
    b4 = a0 + a1 + a2 + a3 + a4
    return min(a0, b1, b2, b3, b4), max(a0, b1, b2, b3, b4)


@numba.njit(cache=True)
def _extrema_inside(u0, u_end, coef, x_end, acc, err, safety, res, base, est):
    """Whether nothing on ``[0, x_end]`` of a step can move the running minimum, maximum
    or largest margin of ``res`` (:func:`_interior_extrema`), nor pass the step's end
    value ``u_end`` tracked after it: the Bernstein enclosures of the continuous
    extension and of its gap to the Hermite interpolant, widened by a rounding term, are
    inside them."""
    x2 = x_end * x_end
    a1 = coef[0] * x_end
    a2 = coef[1] * x2
    a3 = coef[2] * x2 * x_end
    a4 = coef[3] * x2 * x2
    h1 = coef[5] * x_end
    h2 = coef[6] * x2
    h3 = coef[7] * x2 * x_end
    slack = 1e-14 * (abs(u0) + abs(a1) + abs(a2) + abs(a3) + abs(a4) + abs(coef[4])
                     + abs(h1) + abs(h2) + abs(h3))
    lo, hi = _bern4(u0, a1, a2, a3, a4)
    if lo - slack < min(res[2], u_end) or hi + slack > max(res[3], u_end):
        return False
    if est == 0.0:
        return True  # the margin inside is the step end's, tracked next
    glo, ghi = _bern4(u0 - coef[4], a1 - h1, a2 - h2, a3 - h3, a4)
    gap = max(abs(glo), abs(ghi)) + slack
    return base + safety * (acc + err + gap) <= res[1]


@numba.njit(cache=True, inline="always")
def _track(res, value, margin):
    """Running minimum and maximum of the unwidened line, and the largest margin."""
    if value < res[2]:
        res[2] = value
    if value > res[3]:
        res[3] = value
    if margin > res[1]:
        res[1] = margin


@numba.njit(cache=True)
def _note_exit(res, lo, hi, tol, t_a, h, u_old, u_new, widened):
    """Record the first time a step end leaves ``[lo, hi]``: the trajectory itself
    (crossing time interpolated within the step) or its widened bound (at the end)."""
    if u_new < lo - tol or u_new > hi + tol:
        edge = hi if u_new > hi else lo
        frac = 1.0
        if u_new != u_old:
            frac = min(max((edge - u_old) / (u_new - u_old), 0.0), 1.0)
        when = t_a + h * frac
        if when < res[4]:
            res[4] = when
            res[5] = u_new
    elif (widened < lo - tol or widened > hi + tol) and t_a + h < res[4]:
        res[4] = t_a + h
        res[5] = widened


# -- holding at a range end (on_exit "clip" / "warn", docs/engine.md section 5) ---------


@numba.njit(cache=True)
def _crossing_fraction(u0, edge, direction, coef):
    """Fraction ``x`` in [0, 1] of a step at which its continuous extension first passes
    ``edge`` going ``direction`` (+1 up through the top, -1 down through the bottom).

    ``coef`` holds the step's :func:`_dense_coefficients`; the extension is scanned at
    eight points and the first sign change refined by bisection. Returns the end of the
    final bracket, the first fraction known to be past ``edge`` (0 for a start past it).
    """
    c0, c1, c2, c3 = coef[0], coef[1], coef[2], coef[3]
    if direction * (u0 - edge) > 0.0:
        return 0.0
    a = 0.0
    b = 1.0
    for i in range(1, 9):
        x = i / 8.0
        if direction * (u0 + x * (c0 + x * (c1 + x * (c2 + x * c3))) - edge) > 0.0:
            b = x
            break
        a = x
    for _ in range(60):
        mid = 0.5 * (a + b)
        if mid <= a or mid >= b:
            break
        if direction * (u0 + mid * (c0 + mid * (c1 + mid * (c2 + mid * c3))) - edge) > 0.0:
            b = mid
        else:
            a = mid
    return b


@numba.njit(cache=True)
def _held_outputs(t_out, j, t_b, edge, m, widen, mode, out_row, marg_row, margin_op, res, lo,
                  hi, tol):
    """:func:`_outputs` for a trajectory held at ``edge`` up to ``t_b``: every output time
    in between is ``edge``, with the margin ``m`` accumulated up to the hold. One value
    and one margin: they are tracked once, and the widened line is outside ``[lo, hi]``
    from the first of those times or not at all."""
    nt = t_out.size
    first = j
    while j < nt and t_out[j] <= t_b:
        if mode == OUT_ALL:
            out_row[j] = edge
            if margin_op:
                marg_row[j] = m
        j += 1
    if j > first:
        _track(res, edge, m)
        w = edge + widen * m
        if (w < lo - tol or w > hi + tol) and t_out[first] < res[4]:
            res[4] = t_out[first]
            res[5] = w
    return j


@numba.njit(cache=True)
def _next_hold_step(hh, hh_min, r_a, r_b):
    """Next sampling interval [s] of the rate at the end a trajectory is held at.

    ``r_a``, ``r_b`` are the rates at the last two samples, ``hh`` the interval between
    them. The interval doubles while the rate stays put; when the rate heads for zero it
    is aimed 1.5 times as far as the linear prediction of the zero, so that a sign
    change is stepped over (and then found by bisection), not crept up to. It never
    drops below ``hh_min`` (the free step size at the exit).
    """
    d = r_b - r_a
    grow = 2.0 * hh
    if d != 0.0 and d * r_b < 0.0:
        grow = min(grow, 1.5 * hh * abs(r_b / d))
    return max(grow, hh_min)


# -- the proved margin of a bound (docs/margin.md) -------------------------------------


def line_slope_bounds(table) -> np.ndarray:
    """Per line and rational piece of ``table``, a lower bound of ``dR_line/du`` and an
    upper bound of ``|dR_line/du|`` [N s/m] (docs/margin.md §4), flat
    ``((line * P + piece) * 2 + {0, 1})``; ``np.zeros(1)`` when the blend has no
    rational pieces (memberships other than trimf/trapmf), and then nothing is proved.

    On a piece ``R = N(w)/D(w)`` with ``N`` cubic and ``D`` linear and positive, so
    ``R' = M(w)/D(w)^2`` with the cubic ``M = N' D - N D'``. The extremes of ``M`` on the
    piece are at its ends or at the roots of ``M'``; each is widened by a rounding term
    of ``1e-12`` times the size of ``M``'s terms.
    """
    cached = _SLOPES.get(table)
    if cached is not None:
        return cached
    data, index = table.data, table.index
    pieces = int(index[3])
    if pieces == 0:
        out = np.zeros(1)
        _SLOPES[table] = out
        return out
    edges = data[index[4]:index[4] + pieces + 1]
    coef = data[index[5]:index[5] + pieces * 14].reshape(pieces, 14)
    out = np.empty(3 * pieces * 2)
    for p in range(pieces):
        width = edges[p + 1] - edges[p]
        d0, d1 = coef[p, 12], coef[p, 13]
        den = np.array([d0, d0 + d1 * width])
        dmin, dmax = float(np.min(den)), float(np.max(den))
        for line in range(3):
            n0, n1, n2, n3 = coef[p, 4 * line:4 * line + 4]
            m = np.array([n1 * d0 - n0 * d1, 2 * n2 * d0, n2 * d1 + 3 * n3 * d0, 2 * n3 * d1])
            size = (abs(n1 * d0) + abs(n0 * d1) + abs(2 * n2 * d0) * width
                    + (abs(n2 * d1) + abs(3 * n3 * d0)) * width ** 2
                    + abs(2 * n3 * d1) * width ** 3)
            xs = [0.0, width]
            dm = np.array([m[1], 2 * m[2], 3 * m[3]])
            if dm[2] != 0.0 or dm[1] != 0.0:
                roots = np.roots(dm[::-1]) if dm[2] != 0.0 else np.array([-dm[0] / dm[1]])
                xs += [float(r.real) for r in np.atleast_1d(roots)
                       if abs(r.imag) <= 1e-12 * max(1.0, abs(r.real)) and 0.0 < r.real < width]
            vals = [m[0] + x * (m[1] + x * (m[2] + x * m[3])) for x in xs]
            rnd = 1e-12 * size
            lo_m, hi_m = min(vals) - rnd, max(vals) + rnd
            if not dmin > 0.0:
                lo_s, big = -np.inf, np.inf
            else:
                lo_s = lo_m / dmin ** 2 if lo_m < 0 else lo_m / dmax ** 2
                big = max(abs(lo_m), abs(hi_m)) / dmin ** 2
            out[(line * pieces + p) * 2] = lo_s
            out[(line * pieces + p) * 2 + 1] = big
    _SLOPES[table] = out
    return out


_SLOPES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()

# the rounding term: this many times the size of the terms of each polynomial bound
_ROUND = 1e-12

# typed, not literal, degrees: one compiled polynomial helper for every degree
_I0 = np.int64(0)
_I1 = np.int64(1)
_I4 = np.int64(4)


def _binomials(top):
    """``C(n, i)`` and ``1 / C(n, i)`` for ``0 <= i <= n <= top`` (zero elsewhere)."""
    from math import comb

    binom = np.zeros((top + 1, top + 1))
    inverse = np.zeros((top + 1, top + 1))
    for n in range(top + 1):
        for i in range(n + 1):
            binom[n, i] = comb(n, i)
            inverse[n, i] = 1.0 / comb(n, i)
    return binom, inverse


# the proof's polynomials have degree at most 13 (docs/margin.md §3). Tables, because the
# running products of binomials cost a chain of divisions on every step; two small ones,
# because numba will not cache code that holds a large global array
_BINOM, _INV_BINOM = _binomials(13)


@numba.njit(cache=True)
def _bern_range(work, a, n):
    """``(min, max)`` of the Bernstein coefficients of ``sum_i a_i x^i`` (degree ``n``
    <= 13, its coefficients at offset ``a`` of the proof's scratch ``work``) on [0, 1],
    ``b_j = sum_i C(j, i) / C(n, i) a_i``, which enclose its range there, and the size
    ``sum |terms|`` of their computation (for the rounding term)."""
    lo = np.inf
    hi = -np.inf
    size = 0.0
    for j in range(n + 1):
        b = 0.0
        for i in range(j + 1):
            term = _BINOM[j, i] * (_INV_BINOM[n, i] * work[a + i])
            b += term
            size += abs(term)
        lo = min(lo, b)
        hi = max(hi, b)
    return lo, hi, size


@numba.njit(cache=True)
def _poly_mul(work, a, na, b, nb, out):
    """``work[out:out+na+nb+1] = a * b`` for the polynomials of degrees ``na`` and ``nb``
    at offsets ``a`` and ``b`` of the proof's scratch ``work``; the rest of the 14
    places at ``out`` is zeroed."""
    # offsets, not slices, here and in _bern_range and _reparam: the proof calls them a
    # dozen times a step, and each array argument is a struct of seven words to pass
    # (with the offsets typed, a proved step became about 7 % faster)
    for k in range(14):
        work[out + k] = 0.0
    for i in range(na + 1):
        for j in range(nb + 1):
            work[out + i + j] += work[a + i] * work[b + j]


@numba.njit(cache=True)
def _reparam(work, v, xa, xb, out):
    """The quartic ``v`` on ``[xa, xb]`` as a quartic in ``y`` on [0, 1]:
    ``out(y) = v(xa + (xb - xa) y)``, both at offsets of the proof's scratch ``work``."""
    s = xb - xa
    binom = ((1.0, 0.0, 0.0, 0.0, 0.0), (1.0, 1.0, 0.0, 0.0, 0.0), (1.0, 2.0, 1.0, 0.0, 0.0),
             (1.0, 3.0, 3.0, 1.0, 0.0), (1.0, 4.0, 6.0, 4.0, 1.0))
    scale = 1.0
    for i in range(5):
        acc = 0.0
        for k in range(i, 5):
            acc += binom[k][i] * work[v + k] * xa ** (k - i)
        work[out + i] = acc * scale
        scale *= s


# the proof's scratch (``work`` in _trajectory): where each polynomial lives (typed
# offsets, as _I4: a literal would compile _poly_mul once for each)
_WK_W = np.int64(0)  # w(y), the speed through the water in the piece's coordinate (degree 4)
_WK_VR = np.int64(5)  # v(y) on the part (4)
_WK_NUM = np.int64(10)  # N(w(y)) (12)
_WK_DEN = np.int64(24)  # D(w(y)) (4)
_WK_DV = np.int64(29)  # dv/dt (3)
_WK_TMP = np.int64(33)  # a product's scratch (13)
_WK_TN = np.int64(47)  # the thrust's numerator (8), zero-padded to degree 13
_WK_TD = np.int64(61)  # its denominator (1)
_WK_A = np.int64(63)  # D(w) TD (5), zero-padded to degree 13 as the next three
_WK_B = np.int64(77)  # N(w) TD (13)
_WK_C = np.int64(91)  # TN D(w) (12)
_WK_E = np.int64(105)  # dv/dt D(w) TD (8)
_WK_POLY = np.int64(119)  # the defect's numerator P (13)
_WK_AP = np.int64(133)  # a propeller's inflow a(y) (4), or r - u of a feedback law
_WK_V = np.int64(138)  # v(x) on the step (4)
_WK_DVS = np.int64(143)  # its derivative (3)
#: The most places the proof splits one step at (docs/margin.md §3, §9): a step that
#: needs more is not covered, and its bound falls back to the estimate.
MAX_CUTS = 12
_WK_CUTS = np.int64(147)  # the brackets of the splits, two numbers each
_WK_SIZE = _WK_CUTS + 2 * MAX_CUTS


@numba.njit(cache=True)
def _provable(kind, params):
    """Whether the proved margin applies to a force kind (docs/margin.md §7): a thrust
    programme; a propeller whose K_T has degree <= 2 (its thrust is then a polynomial in
    the shaft speed and the inflow, §8); the built-in speed feedback with a gain >= 0 and
    constant limits."""
    if kind == FORCE_PROGRAMME:
        return True
    if kind == FORCE_PROPELLER:
        for j in range(7, params.size):
            if params[j] != 0.0:
                return False
        return True
    if kind == FORCE_FEEDBACK:  # constant limits: a propeller's are not covered yet
        return params[0] >= 0.0 and params.size == FEEDBACK_PARAMS
    return False


@numba.njit(cache=True)
def _slope_near(slopes, line, pieces, piece):
    """The largest ``|R'|`` bound of ``line`` on ``piece`` and two pieces either side
    (a part may overshoot its piece through a piece of zero width into the next)."""
    big = 0.0
    for p in range(max(piece - 2, 0), min(piece + 3, pieces)):
        big = max(big, slopes[(line * pieces + p) * 2 + 1])
    return big


@numba.njit(cache=True)
def _linear_candidate(work, c0, c1):
    """The candidate thrust ``TN = c0 + c1 y``, ``TD = 1`` on a part (a thrust programme,
    linear on the step, or a feedback law's limit): fills ``work``'s TN and TD and
    returns as :func:`_candidate`."""
    for i in range(14):
        work[_WK_TN + i] = 0.0
    work[_WK_TN] = c0
    work[_WK_TN + 1] = c1
    work[_WK_TD] = 1.0
    work[_WK_TD + 1] = 0.0
    return 1, _I1, _I0, abs(c0) + abs(c1), 1.0, 1.0, 0.0


@numba.njit(cache=True)
def _candidate(data, index, slopes, unc, kind, params, cand, vr, shift, q0, q1, sgn, fpiece,
               mmin, work):
    """One candidate thrust of a propeller or of the feedback law on a part of a step,
    as ``TN(y) / TD(y)`` (docs/margin.md §8, §9; a thrust programme's is
    :func:`_linear_candidate`): fills ``work``'s TN and TD and returns ``(status, TN
    degree, TD degree, size of TN, size of TD, min TD, extra)``. ``status`` is 1 to use
    it, 0 to skip it (an infinite thrust limit), -1 when the part is not covered;
    ``extra`` [m/s^2] is added to the candidate's defect bound (a reference just past
    its piece's end)."""
    if kind == FORCE_FEEDBACK and cand != _CAND_DEMAND:
        # a feedback law's limit (params[1] low, params[2] high), skipped when missing
        if not np.isfinite(params[cand]):
            return 0, _I1, _I0, 0.0, 1.0, 1.0, 0.0
        return _linear_candidate(work, params[cand], 0.0)
    tn = work[_WK_TN:_WK_TN + 14]
    td = work[_WK_TD:_WK_TD + 2]
    tmp = work[_WK_TMP:_WK_TMP + 14]
    ap = work[_WK_AP:_WK_AP + 5]
    for i in range(14):
        tn[i] = 0.0
    td[0] = 1.0
    td[1] = 0.0
    if kind == FORCE_PROPELLER:
        # T = rho D^4 s tau (k0 n^2 + a (k1 n + k2 a)) at one corner of (1 - w, c) and
        # one thrust deduction tau, with s the sign of n on the step (degree 8)
        ntau = 1 if unc[U_TPOS] == unc[U_TNEG] else 2
        corner = cand // ntau
        wf = unc[U_W1] if corner // 2 == 0 else unc[U_W2]
        cc = unc[U_C1] if corner % 2 == 0 else unc[U_C2]
        tau = unc[U_TPOS] if cand % ntau == 0 else unc[U_TNEG]
        d = params[0]
        k0 = params[4]
        k1 = params[5] if params.size > 5 else 0.0
        k2 = params[6] if params.size > 6 else 0.0
        g = wf / d
        asize = g * (abs(shift) + abs(cc))
        for i in range(5):
            ap[i] = g * vr[i]
            asize += abs(ap[i])
        ap[0] = g * (vr[0] + shift - cc)
        nsize = abs(q0) + abs(q1)
        for i in range(5):
            tmp[i] = k2 * ap[i]
        tmp[0] += k1 * q0
        tmp[1] += k1 * q1
        _poly_mul(work, _WK_AP, _I4, _WK_TMP, _I4, _WK_TN)
        tn[0] += k0 * q0 * q0
        tn[1] += k0 * 2.0 * q0 * q1
        tn[2] += k0 * q1 * q1
        scl = params[3] * d ** 4 * sgn * tau
        for i in range(9):
            tn[i] *= scl
        size = abs(scl) * (k0 * nsize ** 2 + asize * (abs(k1) * nsize + abs(k2) * asize))
        return 1, 8, 0, size, 1.0, 1.0, 0.0
    # FORCE_FEEDBACK, the demand R_nom(r) + K (r - u) with r on nominal piece fpiece
    pieces = index[3]
    fedge = data[index[4] + fpiece]
    cf = index[5] + fpiece * 14
    r0 = q0 - fedge
    fover = max(0.0, -min(r0, r0 + q1),
                max(r0, r0 + q1) - (data[index[4] + fpiece + 1] - fedge))
    td[0] = data[cf + 12] + data[cf + 13] * r0
    td[1] = data[cf + 13] * q1
    tdmin = min(td[0], td[0] + td[1])
    if fover > 1e-9 * max(1.0, abs(data[0]), abs(data[1])) or not tdmin > 0.0:
        return -1, 0, 0, 0.0, 1.0, 1.0, 0.0
    rsize = abs(r0) + abs(q1)
    tdsize = abs(data[cf + 12]) + abs(data[cf + 13]) * rsize
    # N_nom(r(y)) (degree 3), then + K (r - u) TD with u = v + shift (degree 5)
    nsize = 0.0
    for k in range(4):
        ap[k] = data[cf + k]
        nsize += abs(data[cf + k]) * rsize ** k
    ap[4] = 0.0
    _reparam(work, _WK_AP, r0, r0 + q1, _WK_TMP)
    tmp[5] = 0.0
    usize = abs(q0) + abs(q1) + abs(shift)
    for i in range(5):
        ap[i] = -vr[i]
        usize += abs(vr[i])
    ap[0] += q0 - shift
    ap[1] += q1
    _poly_mul(work, _WK_AP, _I4, _WK_TD, _I1, _WK_TN)
    for i in range(6):
        tn[i] = tmp[i] + params[0] * tn[i]
    size = nsize + params[0] * usize * tdsize
    # a reference just past its piece: the neighbour's R_nom differs by fover (S_p + S_q)
    extra = fover * 2.0 * _slope_near(slopes, np.int64(0), pieces, fpiece) / mmin
    return 1, 5, 1, size, tdsize, tdmin, extra


#: Where the feedback law's demand lies on a part of a step, relative to its limits
#: (:func:`_demand_regime`): crossing one (or not known to be off it), strictly inside
#: both, strictly below the low one throughout, strictly above the high one throughout.
_DEMAND_CROSSES, _DEMAND_INSIDE, _DEMAND_LOW, _DEMAND_HIGH = 0, 1, 2, 3

#: The feedback law's candidates (:func:`_candidate`): its demand, its low limit and its
#: high limit.
_CAND_DEMAND, _CAND_LOW, _CAND_HIGH = 0, 1, 2


@numba.njit(cache=True)
def _demand_side(work, limit, tnd, tdd, tnsize, tdsize):
    """``(above, below)``: whether the demand ``TN/TD`` at ``work``'s TN and TD (degrees
    ``tnd`` and ``tdd``, ``TD > 0``) is above, or below, the finite ``limit`` over the
    whole part. The sign of ``TN - limit TD`` is the side; its Bernstein enclosure is
    widened by the rounding term (docs/margin.md §6)."""
    deg = max(tnd, tdd)
    for i in range(deg + 1):
        td = work[_WK_TD + i] if i <= tdd else 0.0
        work[_WK_POLY + i] = work[_WK_TN + i] - limit * td
    qmin, qmax, bsize = _bern_range(work, _WK_POLY, deg)
    rnd = _ROUND * (tnsize + abs(limit) * tdsize + bsize)
    return qmin > rnd, qmax < -rnd


@numba.njit(cache=True)
def _demand_regime(work, params, tnd, tdd, tnsize, tdsize):
    """Where the feedback law's demand (:func:`_demand_side`) lies against its limits
    ``params[1:3]`` over the whole part: the force ``sat(TN/TD)`` is then the demand
    itself, or one limit, all over it, unless this says :data:`_DEMAND_CROSSES`
    (docs/margin.md §9)."""
    low = params[1]
    high = params[2]
    above_low, below_low = True, False  # a missing limit: below a low one never
    if np.isfinite(low):
        above_low, below_low = _demand_side(work, low, tnd, tdd, tnsize, tdsize)
    above_high, below_high = False, True
    if np.isfinite(high):
        above_high, below_high = _demand_side(work, high, tnd, tdd, tnsize, tdsize)
    if above_high:
        return _DEMAND_HIGH
    if below_low:
        return _DEMAND_LOW
    if above_low and below_high:
        return _DEMAND_INSIDE
    return _DEMAND_CROSSES


@numba.njit(cache=True)
def _piece_defect(data, index, slopes, line, unc, widen, kind, params, xa, xb, h, p_a, p_b,
                  sgn, piece, fpiece, work):
    """``(integral bound [m/s], ok)`` of the defect's positive (lower bound, ``widen``
    < 0) or negative (upper bound) part over ``x`` in ``[xa, xb]`` of a step, on which
    the speed through the water stays on rational ``piece`` (docs/margin.md §3) and, for
    a feedback law, its reference on ``fpiece`` of the nominal line (§9). The force is
    taken at each of its candidates (:func:`_candidate`): the programme, each corner of
    a propeller's uncertainty (§8), or the feedback law's demand and limits (§9). The
    step's continuous extension is the quartic at ``work[_WK_V]``, where
    :func:`_step_defect` puts it."""
    pieces = index[3]
    edge = data[index[4] + piece]
    width = data[index[4] + piece + 1] - edge
    c = index[5] + piece * 14
    w = work[_WK_W:_WK_W + 5]
    vr = work[_WK_VR:_WK_VR + 5]
    num = work[_WK_NUM:_WK_NUM + 14]
    den = work[_WK_DEN:_WK_DEN + 5]
    dv = work[_WK_DV:_WK_DV + 4]
    tmp = work[_WK_TMP:_WK_TMP + 14]
    pa = work[_WK_A:_WK_A + 14]
    pb = work[_WK_B:_WK_B + 14]
    pc = work[_WK_C:_WK_C + 14]
    pe = work[_WK_E:_WK_E + 14]
    poly = work[_WK_POLY:_WK_POLY + 14]
    _reparam(work, _WK_V, xa, xb, _WK_VR)
    for i in range(5):
        w[i] = vr[i]
    w[0] -= edge
    wmin, wmax, _ = _bern_range(work, _WK_W, _I4)
    scale = max(1.0, abs(data[0]), abs(data[1]))
    over = max(0.0, -wmin, wmax - width)
    if over > 1e-9 * scale:
        return 0.0, False
    d0 = data[c + 12]
    d1 = data[c + 13]
    dmin = min(d0 + d1 * max(wmin, 0.0), d0 + d1 * min(wmax, width), d0 + d1 * wmin,
               d0 + d1 * wmax)
    if not dmin > 0.0:
        return 0.0, False
    span = h * (xb - xa)
    # N(w(y)) (degree 12) by Horner, and D(w(y)) (degree 4)
    for i in range(14):
        num[i] = 0.0
    num[0] = data[c + 4 * line + 3]
    deg = np.int64(0)
    for k in range(2, -1, -1):
        _poly_mul(work, _WK_NUM, deg, _WK_W, _I4, _WK_TMP)
        deg += 4
        for i in range(deg + 1):
            num[i] = tmp[i]
        num[0] += data[c + 4 * line + k]
    for i in range(5):
        den[i] = d1 * w[i]
    den[0] += d0
    wsize = 0.0
    for i in range(5):
        wsize += abs(w[i])
    nsize = 0.0
    for k in range(4):
        nsize += abs(data[c + 4 * line + k]) * wsize ** k
    dsize = abs(d0) + abs(d1) * wsize
    # dv/dt along the step (degree 3) and the programme (linear) in y
    vsize = 0.0
    for i in range(1, 5):
        dv[i - 1] = i * w[i] / span
        vsize += abs(dv[i - 1])
    q0 = p_a + (p_b - p_a) * xa
    q1 = (p_b - p_a) * (xb - xa)
    shift = unc[U_SHIFT]
    force = unc[U_FORCE]
    kmax = max(unc[U_KPOS], unc[U_KNEG])
    mmin = min(unc[U_MPOS], unc[U_MNEG])
    # the choices of k and m (docs/margin.md §3), and the candidates of the force
    nk = 1 if unc[U_KNEG] == unc[U_KPOS] else 2
    nm = 1 if unc[U_MNEG] == unc[U_MPOS] else 2
    if kind == FORCE_PROPELLER:
        ncand = (4 if unc[U_SEL] != 0.0 else 1) * (1 if unc[U_TPOS] == unc[U_TNEG] else 2)
    elif kind == FORCE_FEEDBACK:
        ncand = 3
    else:
        ncand = 1
    best = -np.inf  # the largest candidate's bound (programme, propeller)
    s_demand = -np.inf  # the feedback law's: its demand, low and high limits
    s_low = np.inf
    s_high = np.inf
    has_low = False
    has_high = False
    regime = _DEMAND_CROSSES
    for cand in range(ncand):
        if kind == FORCE_FEEDBACK and cand != _CAND_DEMAND and regime != _DEMAND_CROSSES:
            at_it = ((cand == _CAND_LOW and regime == _DEMAND_LOW)
                     or (cand == _CAND_HIGH and regime == _DEMAND_HIGH))
            if not at_it:
                continue  # a limit that is not the force anywhere on the part
        if kind == FORCE_PROGRAMME:
            # directly: through the general _candidate, a proved step took 7 % longer
            status, tnd, tdd, tnsize, tdsize, tdmin, extra = _linear_candidate(work, q0, q1)
        else:
            status, tnd, tdd, tnsize, tdsize, tdmin, extra = _candidate(
                data, index, slopes, unc, kind, params, cand, vr, shift, q0, q1, sgn, fpiece,
                mmin, work)
        if status < 0:
            return 0.0, False
        if status == 0:
            continue
        if kind == FORCE_FEEDBACK and cand == _CAND_DEMAND and extra == 0.0:
            # the demand on one side of each limit throughout: only the candidate that
            # is the force is bounded (docs/margin.md §9)
            regime = _demand_regime(work, params, tnd, tdd, tnsize, tdsize)
            if regime == _DEMAND_LOW or regime == _DEMAND_HIGH:
                continue
        # P = (v' - dF/m) D(w) TD - TN D(w)/m + (k/m) N(w) TD: the defect times D(w) TD
        _poly_mul(work, _WK_DEN, _I4, _WK_TD, tdd, _WK_A)
        _poly_mul(work, _WK_NUM, _I4 * 3, _WK_TD, tdd, _WK_B)
        _poly_mul(work, _WK_TN, tnd, _WK_DEN, _I4, _WK_C)
        _poly_mul(work, _WK_DV, _I4 - 1, _WK_A, _I4 + tdd, _WK_E)
        pdeg = max(12 + tdd, tnd + 4)
        bound = -np.inf
        for choice in range(nk * nm):
            k = unc[U_KPOS] if choice // nm == 0 else unc[U_KNEG]
            m = unc[U_MPOS] if choice % nm == 0 else unc[U_MNEG]
            for i in range(pdeg + 1):
                poly[i] = (k * pb[i] - force * pa[i] - pc[i]) / m + pe[i]
            lo, hi, bsize = _bern_range(work, _WK_POLY, pdeg)
            size = ((vsize + abs(force) / m) * dsize * tdsize + tnsize * dsize / m
                    + k / m * nsize * tdsize + bsize)
            rnd = _ROUND * size
            part = hi + rnd if widen < 0 else rnd - lo
            bound = max(bound, part / (dmin * tdmin))
        bound += extra
        if kind != FORCE_FEEDBACK:
            best = max(best, bound)
        elif cand == _CAND_DEMAND:
            s_demand = bound
        elif cand == _CAND_LOW:
            s_low = bound
            has_low = True
        else:
            s_high = bound
            has_high = True
    if kind == FORCE_FEEDBACK:
        # the lower bound: sat(D) >= lo and sat(D) >= min(D, hi), so the defect is at
        # most min(d_lo, max(d_D, d_hi)); the upper bound mirrors it (§9). On a part
        # where the demand stays on one side of each limit, the force is one candidate
        if regime == _DEMAND_INSIDE:
            best = s_demand
        elif regime == _DEMAND_LOW:
            best = s_low
        elif regime == _DEMAND_HIGH:
            best = s_high
        elif widen < 0:
            inner = max(s_demand, s_high) if has_high else s_demand
            best = min(s_low, inner) if has_low else inner
        else:
            inner = max(s_demand, s_low) if has_low else s_demand
            best = min(s_high, inner) if has_high else inner
    if not np.isfinite(best):
        return 0.0, False
    # a speed within `over` beyond the piece: the neighbour's R differs by at most
    # over * (both slopes) there
    best += kmax / mmin * over * 2.0 * _slope_near(slopes, line, pieces, piece)
    return span * max(best, 0.0), True


@numba.njit(cache=True)
def _piece_of(data, index, w):
    """The rational piece holding the speed ``w`` (clipped to the first and last); a
    bisection on the edges in place, as a slice would cost two reference counts."""
    pieces = index[3]
    edges = index[4]
    a = 0
    z = pieces + 1
    while a < z:
        mid = (a + z) // 2
        if data[edges + mid] <= w:
            a = mid + 1
        else:
            z = mid
    return min(max(a - 1, 0), pieces - 1)


@numba.njit(cache=True)
def _prop_corners(params, unc, u_lo, u_hi, n_lo, n_hi, sgn, delta):
    """A propeller on a step (docs/margin.md §8): ``(slope, inflow)``, an upper bound of
    the open-water ``dT/du`` [N s/m] (of any sign) over the speeds ``[u_lo, u_hi]``, the
    shaft speeds ``[n_lo, n_hi]`` of sign ``sgn`` (and those of the other sign within
    ``delta`` of zero) and every corner of the uncertainty, and the largest ``|a|``
    [1/s] there. ``dT/du = rho D^3 (1 - w) s (k1 n + 2 k2 a)`` is linear in ``n`` and
    ``a``: its largest value is at a corner."""
    d = params[0]
    k1 = params[5] if params.size > 5 else 0.0
    k2 = params[6] if params.size > 6 else 0.0
    ncorner = 4 if unc[U_SEL] != 0.0 else 1
    best = -np.inf
    size = 0.0
    amax = 0.0
    for corner in range(ncorner):
        wf = unc[U_W1] if corner // 2 == 0 else unc[U_W2]
        cc = unc[U_C1] if corner % 2 == 0 else unc[U_C2]
        scl = params[3] * d ** 3 * wf
        for u in (u_lo, u_hi):
            a = wf * (u - cc) / d
            amax = max(amax, abs(a))
            for flip in range(2 if delta > 0.0 else 1):
                s = sgn if flip == 0 else -sgn
                for n in ((n_lo, n_hi) if flip == 0 else (-delta, delta)):
                    best = max(best, scl * s * (k1 * n + 2.0 * k2 * a))
                    size = max(size, scl * (abs(k1 * n) + abs(2.0 * k2 * a)))
    return best + _ROUND * size, amax * (1.0 + _ROUND)


@numba.njit(cache=True)
def _step_defect(data, index, slopes, line, unc, widen, kind, params, coef, u0, u1, h, p_a,
                 p_b, z, work):
    """Bound the defect of one accepted step of a bound: ``(growth [m/s], lip [1/s], ok)``
    such that the margin ``z`` after the step is ``exp(lip h) (z + growth)``
    (docs/margin.md §2-§5, §8, §9). ``p_a``, ``p_b`` are the programme's values at the
    step's ends: thrust, shaft speed or speed reference by ``kind``. ``ok`` is False
    when the step is not covered: its speed leaves the range, or spans several pieces
    without being monotone; a shaft speed changes sign inside it; or it is split in too
    many places; or ``lip h > 0.69`` (then ``lip`` is returned, else 0)."""
    shift = unc[U_SHIFT]
    v = work[_WK_V:_WK_V + 5]
    v[0] = u0 - shift
    for i in range(4):
        v[i + 1] = coef[i]
    # the extension's end against the step's end (rounding): the margin takes the gap
    gap = abs(u0 + (coef[0] + (coef[1] + (coef[2] + coef[3]))) - u1)
    vmin, vmax, _ = _bern_range(work, _WK_V, _I4)
    lo = data[0]
    hi = data[1]
    tol = 1e-9 * max(1.0, abs(lo), abs(hi))
    if vmin < lo - tol or vmax > hi + tol:
        return 0.0, 0.0, False
    kmax = max(unc[U_KPOS], unc[U_KNEG])
    mmin = min(unc[U_MPOS], unc[U_MNEG])
    pieces = index[3]
    # a propeller: the sign of n on the step. Steps end where n passes zero, so n has one
    # sign but for a rounding-sized sliver at an end, which is bounded apart (§8)
    sgn = 0.0
    delta = 0.0
    phi = 0.0
    if kind == FORCE_PROPELLER and max(abs(p_a), abs(p_b)) > 0.0:
        sgn = 1.0 if p_a + p_b > 0.0 else -1.0
        delta = max(0.0, -sgn * p_a, -sgn * p_b)
        if delta > 0.0:
            phi = delta / abs(p_b - p_a)
    # where the step is split: brackets [a, b] of a crossing, the part before ending at
    # b and the one after starting at a
    cuts = work[_WK_CUTS:_WK_CUTS + 2 * MAX_CUTS]
    nc = 0
    pa = _piece_of(data, index, vmin)
    pb = _piece_of(data, index, vmax)
    if pb > pa:
        # kinks crossed: split where the (monotone) extension reaches each (§3)
        dv = work[_WK_DVS:_WK_DVS + 4]
        for i in range(1, 5):
            dv[i - 1] = i * v[i]
        dlo, dhi, _ = _bern_range(work, _WK_DVS, _I4 - 1)
        if not (dlo > 0.0 or dhi < 0.0) or pb - pa > MAX_CUTS:
            return 0.0, 0.0, False
        up = dlo > 0.0
        for p in range(pa + 1, pb + 1):
            kap = data[index[4] + p]
            a = 0.0
            b = 1.0
            for _ in range(80):
                mid = 0.5 * (a + b)
                if mid <= a or mid >= b:
                    break
                val = v[0] + mid * (v[1] + mid * (v[2] + mid * (v[3] + mid * v[4])))
                if (val < kap) == up:
                    a = mid
                else:
                    b = mid
            cuts[2 * nc] = a
            cuts[2 * nc + 1] = b
            nc += 1
    if kind == FORCE_FEEDBACK:
        # the reference crossing a kink of the nominal line (it is linear on the step)
        if p_a != p_b:
            for j in range(1, pieces):
                e = data[index[4] + j]
                if min(p_a, p_b) < e < max(p_a, p_b):
                    if nc >= MAX_CUTS:
                        return 0.0, 0.0, False
                    x = (e - p_a) / (p_b - p_a)
                    cuts[2 * nc] = max(0.0, x - 1e-12)
                    cuts[2 * nc + 1] = min(1.0, x + 1e-12)
                    nc += 1
    # brackets in order of their starts (insertion sort)
    for i in range(1, nc):
        a = cuts[2 * i]
        b = cuts[2 * i + 1]
        j = i - 1
        while j >= 0 and cuts[2 * j] > a:
            cuts[2 * j + 2] = cuts[2 * j]
            cuts[2 * j + 3] = cuts[2 * j + 1]
            j -= 1
        cuts[2 * j + 2] = a
        cuts[2 * j + 3] = b
    grow = 0.0
    for i in range(nc + 1):
        xa = 0.0 if i == 0 else cuts[2 * i - 2]
        xb = 1.0 if i == nc else cuts[2 * i + 1]
        if not xb > xa:
            continue
        xm = 0.5 * (xa + xb)
        vm = v[0] + xm * (v[1] + xm * (v[2] + xm * (v[3] + xm * v[4])))
        piece = _piece_of(data, index, vm)
        fpiece = 0
        if kind == FORCE_FEEDBACK:
            fpiece = _piece_of(data, index, p_a + (p_b - p_a) * xm)
        g, ok = _piece_defect(data, index, slopes, line, unc, widen, kind, params, xa, xb, h,
                              p_a, p_b, sgn, piece, fpiece, work)
        if not ok:
            return 0.0, 0.0, False
        grow += g
    # one-sided Lipschitz rate (docs/margin.md §2, §4, §8): the slope in u of the net
    # force, the force's and the resistance's together, on the speeds between the bound
    # and the extension. The margin at most doubles over the step (checked below), so
    # they are within 2 (z + growth) of the extension. `spare` leaves room for the term
    # of a shaft speed's zero, added below (§8)
    spare = 1e-12 * max(1.0, abs(lo), abs(hi))
    reach = 2.0 * (z + grow + gap + spare)
    q0 = _piece_of(data, index, vmin - reach)
    q1 = _piece_of(data, index, vmax + reach)
    least = np.inf
    for p in range(q0, q1 + 1):
        least = min(least, slopes[(line * pieces + p) * 2])
    # -d(k(X) X)/du, the factor on R between k_min and k_max
    slope = -(min(unc[U_KPOS], unc[U_KNEG]) if least >= 0.0 else kmax) * least
    amax = 0.0
    if kind == FORCE_PROPELLER and sgn != 0.0:
        rise, amax = _prop_corners(params, unc, vmin - reach + shift, vmax + reach + shift,
                                   min(p_a, p_b), max(p_a, p_b), sgn, delta)
        # (1 - t_d) T, with 1 - t_d chosen by the sign of T
        slope += rise * (max(unc[U_TPOS], unc[U_TNEG]) if rise >= 0.0
                         else min(unc[U_TPOS], unc[U_TNEG]))
    elif kind == FORCE_FEEDBACK and not (np.isfinite(params[1]) or np.isfinite(params[2])):
        slope -= params[0]  # with a limit, saturation may flatten it: then only <= 0
    lip = max(0.0, slope) / mmin
    if not lip * h <= 0.69:
        return 0.0, lip, False  # lip says how short a covered step must be
    if delta > 0.0:
        # n of the wrong sign on the fraction phi of the step: the thrust used there is off
        # by at most `jump`
        k1 = params[5] if params.size > 5 else 0.0
        k2 = params[6] if params.size > 6 else 0.0
        jump = 2.0 * params[3] * params[0] ** 4 * max(unc[U_TPOS], unc[U_TNEG]) * (
            params[4] * delta ** 2 + abs(k1) * amax * delta + abs(k2) * amax ** 2)
        sliver = phi * h * jump / mmin
        if not sliver <= spare:
            return 0.0, 0.0, False
        grow += sliver
    return grow + gap, lip, True


# -- one trajectory, entirely compiled ------------------------------------------------


@numba.njit(cache=True)
def _trajectory(data, index, line, unc, kind, times, values, row, params, user, stops,
                t_out, u0, h0, max_step, rtol, atol, max_steps, mode, widen, safety, out_row,
                marg_row, margin_op, hold, slopes, res):
    """Integrate one trajectory from ``t_out[0]`` to ``t_out[-1]``; fill ``res``.

    ``stops`` are the sorted corner times of the force programme (steps end there);
    ``unc`` is the line's parameter row (:data:`U_FIELDS`). With ``hold`` 1 a
    trajectory that leaves its range ``[lo, hi] + U_SHIFT`` is stopped where it crosses
    (the step cut there on the continuous extension) and held at that end while its
    rate there points outward, then released when it turns inward (docs/engine.md §5);
    with 0 it carries on along the blend's extension.

    No step is longer than ``max_step`` [s]. A user force (``FORCE_NJIT``) is evaluated
    one-sided at a stop: a stage at a step's end that is a stop just before it, the
    first stage of a step that starts at one just after it, so a jump declared there is
    never seen from the wrong side. A run whose stages see the force flip sign in
    :data:`CHATTER_STEPS` steps shorter than the horizon over ``max_steps``, within as
    many times that step of time (a pace at which the run could not finish anyway),
    stops with status 3 (chattering); any failure leaves its time and speed in
    ``res[8:10]``.

    **The proved margin.** For a bound (``widen`` != 0) under a force of
    :data:`PROVED_FORCES` (:func:`_provable`), with
    ``slopes`` from :func:`line_slope_bounds`, the margin is not the error estimate but
    the proved one of docs/margin.md: each accepted step's defect is bounded over the
    whole step (:func:`_step_defect`) and accumulated. A step that cannot be covered
    turns the estimate back on for the rest of the run; ``res[10]`` is 1 when every
    step was proved.
    """
    shift = unc[U_SHIFT]
    # the lines bound R where their argument u - shift is in the range
    lo = data[0] + shift
    hi = data[1] + shift
    tol = 1e-12 * max(1.0, abs(lo), abs(hi))
    kinks = data[index[2]:index[2] + index[1]]
    t = t_out[0]
    t_end = t_out[-1]
    u = u0
    res[0] = u0
    res[1] = 0.0
    res[4] = np.inf
    res[5] = 0.0
    res[6] = 0.0
    res[7] = 0.0
    res[8] = np.inf
    res[9] = 0.0
    res[11] = 0.0
    j = np.int64(1)  # typed, not literal: one compiled _outputs for every caller
    if mode == OUT_ALL:
        out_row[0] = u0
        if margin_op:
            marg_row[0] = 0.0
    res[2] = u0
    res[3] = u0
    if t_end <= t:
        return
    ks = np.empty(7)
    coef = np.empty(8)
    seg = _segment(times, t)
    on = _segment_line(times, values, row, seg)  # the programme on that segment
    ff = _feedforward(kind, data, index, on)
    piece = np.int64(0)  # the blend's piece of the last evaluation: tried first next time
    ks[0], piece = _rate(kind, _on_line(on, t), ff, params, user, data, index, line, unc,
                         t, u, piece)
    h = min(h0, t_end - t, max_step)
    h_free = h  # the step size the error control wants, before a stop or a kink cuts it
    acc = 0.0
    steps = 0
    istop = _count_at_most(stops, t)
    # chattering: stage rates of both signs, each above thr, in short steps, counted
    # from t_flips on (_count_flip)
    thr = CHATTER_RATE * data[8] * max(1.0, abs(lo), abs(hi)) / unc[U_MPOS]
    h_floor = (t_end - t) / max_steps
    flips = 0
    t_flips = t
    # the proved margin (docs/margin.md): zacc, accumulated; est 1 adds the estimate
    prove = (widen != 0.0 and index[3] > 0 and slopes.size > 1 and _provable(kind, params))
    zacc = 0.0
    est = 0.0 if prove else 1.0
    res[10] = 1.0 if prove else 0.0
    retries = 0  # steps the proof did not cover, retried shorter
    # the longest step whose lip h the proof covers, from the last proved step's lip:
    # where the net force grows with speed (a hump of R) the error control alone
    # would take steps the proof then refuses
    lip_cap = np.inf
    work = np.empty(_WK_SIZE if prove else 1)  # the proof's scratch
    sub = np.empty(4)  # a step's extension, up to where it leaves the range
    # held at an end: +1 at hi, -1 at lo, 0 free. While held, each pass evaluates the
    # rate there once, at t_q: at t itself (phase 0, just after the exit or a corner), at
    # the end of the next sample (1), or halfway through the bracket [t_a, t_b] of a turn
    # inward (2). r_held is the last rate sampled there and hh the sampling interval.
    held = 0
    phase = 0
    t_q = t
    t_a = t
    t_b = t
    r_b = 0.0
    r_held = 0.0
    hh = 0.0
    hh_min = 0.0
    hit = False
    while t < t_end:
        steps += 1
        if steps > max_steps:
            res[6] = 1.0
            break
        t_stop = stops[istop] if istop < stops.size and stops[istop] < t_end else t_end
        if held == 0:
            h = min(h, max_step, lip_cap)
            hit = t + h * (1.0 + 1e-9) >= t_stop - 1e-15 * abs(t_stop)
            if hit:
                h = t_stop - t
            stages = 6
        else:
            if phase == 0:
                t_q = t
            elif phase == 2:
                t_q = 0.5 * (t_a + t_b)
            elif kind == FORCE_PROGRAMME or t + hh * (1.0 + 1e-9) >= t_stop - 1e-15 * abs(t_stop):
                # a programme's rate is linear in t on a segment: its end decides
                t_q = t_stop
            else:
                t_q = t + hh
            stages = 1
        # the one place the rate is evaluated in the loop (for compile time): the six
        # stages of a free step, or the rate at the end of a held one
        r_q = 0.0
        for s in range(1, stages + 1):
            if held == 0:
                v = _stage_speed(u, h, ks, s)
                ts = t + _C[s] * h
                if kind == FORCE_NJIT and hit and ts >= t_stop:
                    ts = np.nextafter(t_stop, -np.inf)  # one-sided at a stop
            else:
                v = u
                ts = t_q
            val, piece = _rate(kind, _on_line(on, ts), ff, params, user, data, index,
                               line, unc, ts, v, piece)
            if held == 0:
                ks[s] = val
            else:
                r_q = val
        if held != 0:
            inward = held * r_q < 0.0
            if phase == 1 and not inward:
                # still pushed outward at the sample's end: held up to it
                t_b = t_q
            elif phase == 1:
                t_a = t
                t_b = t_q
                r_b = r_q
                phase = 2
            elif phase == 2:
                if inward:
                    t_b = t_q
                    r_b = r_q
                else:
                    t_a = t_q
            if phase == 2 and t_a < 0.5 * (t_a + t_b) < t_b:
                continue  # bisect on
            if phase != 0:
                if mode != OUT_FINAL:
                    j = _held_outputs(t_out, j, t_b, u, zacc + est * safety * acc,
                                      widen, mode, out_row, marg_row, margin_op, res, lo, hi,
                                      tol)
                t = t_b
                if t >= t_stop:
                    # a corner: the next segment's one-sided rate decides, next time round
                    seg = _segment(times, t)
                    on = _segment_line(times, values, row, seg)
                    ff = _feedforward(kind, data, index, on)
                    while istop < stops.size and stops[istop] <= t:
                        istop += 1
                    phase = 0
                    continue
                if phase == 1:
                    hh = min(_next_hold_step(hh, hh_min, r_held, r_q), max_step)
                    r_held = r_q
                    continue
                r_q = r_b  # the first rate found pointing inward, at t_b
                inward = True
            if inward:
                held = 0
                ks[0] = r_q
                h = hh_min
            else:
                r_held = r_q
                phase = 1
            continue
        u_new = u + h * (_A[6, 0] * ks[0] + _A[6, 2] * ks[2] + _A[6, 3] * ks[3]
                         + _A[6, 4] * ks[4] + _A[6, 5] * ks[5])
        if not np.isfinite(u_new) or not np.isfinite(ks[6]):
            res[6] = 2.0
            break
        if h < h_floor and _flips(ks, thr):
            if flips == 0 or t - t_flips > CHATTER_STEPS * h_floor:
                flips = 0
                t_flips = t
            flips += 1
            if flips >= CHATTER_STEPS:
                res[6] = 3.0
                break
        err = _error(h, ks)
        ratio = err / (atol + rtol * max(abs(u), abs(u_new)))
        cut = min(_kink_fraction(kinks, u - shift, u_new - shift),
                  _saturation_fraction(kind, times, values, row, seg, params, data,
                                       index, t, u, t + h, u_new, ff))
        h_next, h_free = _step_sizes(h, ratio, cut, h_free, max_step)
        if ratio <= 1.0 and cut >= 1.0:
            t_new = t_stop if hit else t + h
            # with hold, a step that leaves is cut where it crosses the end (x of it)
            crossed = hold != 0 and (u_new > hi + tol or u_new < lo - tol)
            x = 1.0
            u_end = u_new
            if mode != OUT_FINAL or crossed or prove:
                _dense_coefficients(u, u_new, h, ks, coef)
            if crossed:
                held = 1 if u_new > hi else -1
                u_end = hi if held > 0 else lo
                x = _crossing_fraction(u, u_end, held, coef)
                if x < 1.0:
                    t_new = t + x * h
                    hit = False
            if prove and est == 0.0 and t_new > t:
                # a step cut where it leaves the range is bounded up to the cut, x of it:
                # its outputs before the exit are still claimed (none when it starts past)
                for i in range(4):
                    sub[i] = coef[i] * x ** (i + 1)
                u_b = u_new if x >= 1.0 else u + (sub[0] + (sub[1] + (sub[2] + sub[3])))
                p_a = _programme(times, values, row, seg, t)
                p_b = _programme(times, values, row, seg, t_new)
                grow, lip, good = _step_defect(data, index, slopes, line, unc, widen, kind,
                                               params, sub, u, u_b, t_new - t, p_a, p_b,
                                               zacc, work)
                if good:
                    zacc = np.exp(lip * (t_new - t)) * (zacc + grow)
                    lip_cap = _lip_cap(lip, h_floor)
                elif retries < PROOF_RETRIES and 0.5 * h >= h_floor:
                    # a shorter step is often covered (its speed monotone over a kink, or
                    # lip h small enough): retry it at half, nothing of it kept
                    retries += 1
                    held = 0
                    if lip > 0.0:  # refused for lip h: cap it (other refusals keep the cap)
                        lip_cap = _lip_cap(lip, h_floor)
                    h = min(0.5 * h, lip_cap)
                    h_free = h
                    continue
                else:
                    est = 1.0  # not covered: the estimate from here on
                    res[10] = 0.0
                    lip_cap = np.inf
            # an output inside the step evaluates the extension: Horner's rounding,
            # at most 2e-15 sum |terms| (docs/margin.md §6); zero for a ship at rest
            base = zacc
            if prove:
                base += 2e-15 * (abs(u) + abs(coef[0]) + abs(coef[1]) + abs(coef[2])
                                 + abs(coef[3]))
            if mode != OUT_FINAL:
                j = _outputs(t_out, j, t, h, t_new, u, u_end, ks, acc, err, safety, widen,
                             mode, out_row, marg_row, margin_op, res, lo, hi, tol, coef, base,
                             est)
                _interior_extrema(u, u_new, h, ks, coef, acc, err, safety, res, x, base, est)
            acc += err
            if crossed:
                if t_new < res[4]:
                    res[4] = t_new
                    res[5] = u_new
            else:
                _note_exit(res, lo, hi, tol, t, h, u, u_new,
                           u_new + widen * (base + est * safety * acc))
            _track(res, u_end, base + est * safety * acc)
            u_start = u
            u = u_end
            t = t_new
            if hit:
                # past a corner: the programme's next segment, one-sided from here
                seg = _segment(times, t)
                on = _segment_line(times, values, row, seg)
                ff = _feedforward(kind, data, index, on)
                while istop < stops.size and stops[istop] <= t:
                    istop += 1
            if crossed:
                # held from here: its rate at the end is checked at t next time round
                phase = 0
                hh = min(h_next, max_step)
                hh_min = hh
            else:
                if hit:
                    # one-sided just after a stop for a user force; not aimed at a kink
                    # (as the lockstep, whose rate there comes after its accept)
                    ts = np.nextafter(t, np.inf) if kind == FORCE_NJIT else t
                    ks[0], piece = _rate(kind, _on_line(on, ts), ff, params, user, data,
                                         index, line, unc, ts, u, piece)
                else:
                    h_next = _aimed_step(kinks, shift, hold, lo, hi, u_start, u, ks[0],
                                         ks[6], h_next)
                    ks[0] = ks[6]
        h = h_next
    res[0] = u
    res[7] = steps
    res[11] = retries
    if res[6] != 0.0:
        res[8] = t
        res[9] = u


@numba.njit(cache=True)
def _flips(ks, thr):
    """True when a step's stage rates take both signs, each beyond ``thr`` [m/s^2]."""
    lo = 0.0
    hi = 0.0
    for i in range(7):
        lo = min(lo, ks[i])
        hi = max(hi, ks[i])
    return lo < -thr and hi > thr


@numba.njit(cache=True, parallel=True)
def integrate_batch(data, index, unc, lines, widens, margin_ops, kind, times, values,
                    params, user, stops, t_out, u0, h0, max_step, rtol, atol, max_steps, mode,
                    safety, hold, slopes, out, margin, res):
    """Integrate ``len(lines)`` lines for each of ``len(u0)`` scenarios, in parallel.

    ``out`` has shape ``(lines, n, nt)`` and ``margin`` ``(n, nt)`` for ``OUT_ALL``
    (any shape otherwise); ``res`` is ``(lines, n, len(RESULT_FIELDS))``. Line ``k``
    is a bound to widen in the direction ``widens[k]`` (-1 lower, +1 upper, 0 for the
    nominal), whose margin is kept as the first (``margin_ops[k] == 1``) or the second
    (2) bound's; the outputs of both are widened by the larger (:func:`_widen`), which
    ``margin`` then holds. ``values`` has one row, or one per scenario, and so has
    ``unc``, the ``(rows, 3 lines, U_FIELDS)`` parameter rows; ``slopes`` is
    :func:`line_slope_bounds` of the table (the proved margin of the bounds under a
    force of :data:`PROVED_FORCES`),
    or ``np.zeros(1)`` for the estimate. No step is longer than
    ``max_step`` [s] (inf for no limit), and none crosses a time in ``stops``.
    ``hold`` (int64) 1 holds
    a trajectory that leaves its range at the end it crossed while its rate points out
    (:func:`_trajectory`), 0 lets it carry on along the blend's extension.
    Below :data:`PARALLEL_BATCH_MIN` scenarios call :func:`integrate_serial`: the same
    scenarios, one after the other.
    """
    for i in numba.prange(u0.size):
        _scenario(np.int64(i), data, index, unc, lines, widens, margin_ops, kind,
                  times, values, params, user, stops, t_out, u0, h0, max_step, rtol, atol,
                  max_steps, mode, safety, hold, slopes, out, margin, res)


@numba.njit(cache=True)
def integrate_serial(data, index, unc, lines, widens, margin_ops, kind, times, values,
                     params, user, stops, t_out, u0, h0, max_step, rtol, atol, max_steps,
                     mode, safety, hold, slopes, out, margin, res):
    """:func:`integrate_batch` on one thread, the same :func:`_scenario` for each: the
    same bits. A few scenarios gain little from a second thread, and numba's parallel
    loop costs about 4 s more to compile (EPYC, cold cache): a first small run does
    not pay it."""
    for i in range(u0.size):
        _scenario(np.int64(i), data, index, unc, lines, widens, margin_ops, kind,
                  times, values, params, user, stops, t_out, u0, h0, max_step, rtol, atol,
                  max_steps, mode, safety, hold, slopes, out, margin, res)


@numba.njit(cache=True)
def _scenario(i, data, index, unc, lines, widens, margin_ops, kind, times, values,
              params, user, stops, t_out, u0, h0, max_step, rtol, atol, max_steps, mode, safety,
              hold, slopes, out, margin, res):
    """Every line of scenario ``i`` (the body of :func:`integrate_batch`'s parallel loop,
    kept out of it so that the parallel part compiles quickly)."""
    nt = t_out.size if mode == OUT_ALL else 1
    row = np.int64(0) if values.shape[0] == 1 else i
    urow = unc[0] if unc.shape[0] == 1 else unc[i]
    scratch = np.zeros(nt)  # the first bound's own margins
    for k in range(lines.size):
        if mode == OUT_ALL:
            out_row = out[k, i]
            marg_row = scratch if margin_ops[k] == 1 else margin[i]
        else:
            out_row = out[0, 0]
            marg_row = margin[0]
        _trajectory(data, index, lines[k], urow[lines[k]], kind, times, values, row,
                    params,
                    user, stops, t_out, u0[i], h0, max_step, rtol, atol, max_steps, mode,
                    widens[k],
                    safety, out_row, marg_row, margin_ops[k], hold, slopes, res[k, i])
    if mode == OUT_ALL:
        _widen(data, widens, margin_ops, lines, urow, out[:, i], scratch, margin[i])


def outward(v, w):
    """``v`` [m/s] moved by at least one unit in the last place in the direction ``w``
    (+1 or -1; scalars or arrays): how a widened bound is rounded outward
    (docs/margin.md §6). ``|v| 2.3e-16`` exceeds the spacing ``|v| 2^-52`` of the
    doubles at ``v``, so the sum rounds past it.

    np.nextafter, a call per output in compiled code, made the widening pass twice as
    slow.
    """
    return v + w * (abs(v) * 2.3e-16 + 5e-324)


_outward = numba.njit(cache=True, inline="always")(outward)


@numba.njit(cache=True)
def _widen(data, widens, margin_ops, lines, urow, rows, first, second):
    """Widen each bound's outputs outward by the common margin, the larger of the two
    bounds' own (``first``: the line with margin op 1, ``second``: op 2), and leave
    that common margin in ``second``.

    A bound whose own margin keeps it inside the range is clipped to the range's end:
    its exact bounding speed, and so the true speed, is then inside, and the end is
    itself a bound (a ship at rest at the bottom of the range stays there exactly).
    """
    lo = data[0]
    hi = data[1]
    has_first = False
    has_second = False
    for k in range(widens.size):
        if margin_ops[k] == 1:
            has_first = True
        elif margin_ops[k] == 2:
            has_second = True
    nt = second.size
    for j in range(nt):
        m1 = first[j] if has_first else 0.0
        m2 = second[j] if has_second else 0.0
        common = max(m1, m2)
        for k in range(widens.size):
            w = widens[k]
            if w == 0.0 or margin_ops[k] == 0:
                continue
            own = m1 if margin_ops[k] == 1 else m2
            shift = urow[lines[k], U_SHIFT]
            raw = rows[k, j]
            v = raw + w * common
            if common > 0.0:
                v = _outward(v, w)  # the widening rounded outward
            if w < 0 and raw - own >= lo + shift:
                v = max(v, lo + shift)
            elif w > 0 and raw + own <= hi + shift:
                v = min(v, hi + shift)
            rows[k, j] = v
        second[j] = common


def compiled_for(kernel, args):
    """``kernel``'s compiled function for the types of ``args``, to call without
    numba's dispatch: the same machine code, but no type resolution of each argument
    on every call (about 0.16 us of ``one_step``'s 11, EPYC).

    It calls ``kernel(*args)`` once, which compiles it for those types or loads it
    from the cache. The function it returns unboxes its arguments as these types
    without checking them, so call it only with arguments of exactly the same types
    (the same dtypes, dimensions and layouts for arrays).
    """
    kernel(*args)
    return kernel.get_overload(tuple(kernel.typeof_pyval(a) for a in args))


@numba.njit(cache=True)
def one_step(data, index, line, unc, thrust, dt, h0, rtol, atol, u0, user):
    """:func:`step_one`'s speed [m/s] when one integration step covers ``dt`` [s], else
    NaN; the arguments are :func:`step_one`'s, but for its ``max_steps`` (at least 1).

    A control loop's short step is usually one Dormand-Prince step that the error
    control accepts, that crosses no kink of the blend and that stays in the range.
    Where the first trial step ``h0`` covers ``dt`` (else this is NaN), that is
    :func:`_trajectory`'s first step, and this computes it with the same operations
    in the same order, so the speed is :func:`step_one`'s to the bit
    (``tests/test_engine.py``), without the trajectory's set-up: about 0.5 us of
    compiled time instead of 1.0 us (EPYC, container ship, ``dt = 1 s``). Anything
    else (a rejection, a kink that would cut the step, a speed that ends outside the
    range, even within rounding of an end, or is not finite) gives NaN: then call
    :func:`step_one`. A bound's speed is widened
    as :func:`step_one` widens it. Kept apart from it, so
    that its callers do not compile the trajectory once more.
    """
    # a constant programme's value on its one segment is the thrust itself
    return _one_step(data, index, line, unc, np.int64(FORCE_PROGRAMME), thrust, data, dt,
                     h0, rtol, atol, u0, user)


@numba.njit(cache=True)
def one_shaft_step(data, index, unc, params, shaft_speed, dt, h0, rtol, atol, u0, user):
    """The nominal line's speed [m/s] after ``dt`` [s] at a constant ``shaft_speed``
    [rev/s] of the propeller whose :attr:`~fuzzyship.propulsion.Propeller.kernel_params`
    are ``params``, when one integration step covers ``dt``, else NaN: :func:`one_step`
    for the propeller's force, the first step of :func:`_trajectory` under a constant
    shaft-speed programme to the bit (``tests/test_model.py``).

    The nominal line only: a bound's margin under a shaft speed is the trajectory's
    proved one (docs/margin.md), which a single unproved step does not give, so the
    bounds take the general path (:func:`fuzzyship.simulate.step_line`).
    """
    return _one_step(data, index, np.int64(0), unc, np.int64(FORCE_PROPELLER), shaft_speed,
                     params, dt, h0, rtol, atol, u0, user)


@numba.njit(cache=True, inline="always")
def _one_step(data, index, line, unc, kind, p, params, dt, h0, rtol, atol, u0, user):
    """One accepted Dormand-Prince step over ``dt`` under the force ``kind`` with the
    constant programme value ``p`` and ``params`` (:func:`_rate`), or NaN: the one body
    of :func:`one_step` and :func:`one_shaft_step`."""
    if not 0.0 < dt <= h0:  # step_one's first step would be shorter than dt
        return np.nan
    shift = unc[U_SHIFT]
    lo = data[0] + shift
    hi = data[1] + shift
    ks = np.empty(7)
    piece = np.int64(0)
    ks[0], piece = _rate(kind, p, np.nan, params, user, data, index, line, unc, 0.0, u0,
                         piece)
    for s in range(1, 7):
        v = _stage_speed(u0, dt, ks, s)
        ks[s], piece = _rate(kind, p, np.nan, params, user, data, index, line, unc,
                             _C[s] * dt, v, piece)
    u_new = u0 + dt * (_A[6, 0] * ks[0] + _A[6, 2] * ks[2] + _A[6, 3] * ks[3]
                       + _A[6, 4] * ks[4] + _A[6, 5] * ks[5])
    # in the range itself: a speed past an end, even within the trajectory's rounding
    # slack, is its caller's to report (step_one and the general paths)
    if not (np.isfinite(u_new) and np.isfinite(ks[6]) and lo <= u_new <= hi):
        return np.nan
    err = _error(dt, ks)
    ratio = err / (atol + rtol * max(abs(u0), abs(u_new)))
    kinks = data[index[2]:index[2] + index[1]]
    if ratio <= 1.0 and _kink_fraction(kinks, u0 - shift, u_new - shift) >= 1.0:
        w = WIDENING[line]
        if w != 0.0 and err > 0.0:
            # a bound, moved outward by its margin as step_one moves it
            return _outward(u_new + w * (MARGIN_SAFETY * err), w)
        return u_new
    return np.nan


@numba.njit(cache=True)
def step_one(data, index, line, unc, thrust, dt, h0, rtol, atol, max_steps, u0,
             user):
    """Speed [m/s] after ``dt`` [s] under constant ``thrust`` [N]; the engine's scalar
    entry for :meth:`SurgeModel.step`.

    ``unc`` is the line's parameter row (:data:`U_FIELDS`): its ``U_FORCE`` is an extra
    force [N] and its ``U_SHIFT`` a current [m/s], so the range the line holds on is
    ``[lo, hi] + U_SHIFT``. Returns ``(speed, status, exit_time, exit_speed)``: the
    final speed, the status code (:data:`STATUS`), and the first exit from
    that range (the time [s] from the start of the step, interpolated within the
    integration step that crossed, and the speed [m/s] at that step's end; ``inf`` and
    0 if none). Past an exit the blend is extrapolated, so the speed is not bounded
    there. (``user`` is only the slot for a user force: pass :data:`no_user_force`.)

    **Any dt.** The force is constant, so the ODE is autonomous and its solution
    monotone. The work is capped: after :data:`SETTLE_STEPS` steps, if the speed ``u``
    reached brackets an equilibrium, ``f(u - d) >= 0 >= f(u + d)`` with ``d`` the
    absolute tolerance, the solution stays within ``d`` of ``u`` for ever (it cannot
    cross ``u +- d``), and ``u`` is returned; otherwise the run goes on to
    ``max_steps``. A run that has left the range stops at the first cap with its exit
    and status 0: past the exit the line is extrapolated, and by monotonicity the
    speed stays beyond the end it crossed. The speed returned is then where the steps
    ran out, not at ``dt``: callers clip it to that end, as all of them do.

    **Bounds are widened.** A bound's line (``line`` 1 or 2, :data:`blend.WIDENING
    <fuzzyship.blend.WIDENING>`) returns its final speed moved outward by its margin:
    :data:`MARGIN_SAFETY` times the accumulated error estimates (plus, at a settled
    equilibrium, the distance the settled speed moved), rounded outward (:func:`outward`),
    so that a bound stepped from its own previous value keeps enclosing the true ship
    where the line meets R; the exit is that of the unwidened speed. The nominal is not
    widened.

    :func:`one_step` gives the same speed at half the cost whenever one integration
    step covers ``dt``: try it first."""
    return _step_one(data, index, line, unc, np.int64(FORCE_PROGRAMME), thrust, np.empty(0),
                     dt, h0, rtol, atol, max_steps, u0, user)


@numba.njit(cache=True)
def step_shaft_one(data, index, unc, params, shaft_speed, dt, h0, rtol, atol, max_steps,
                   u0, user):
    """:func:`step_one` for the nominal line under a constant ``shaft_speed`` [rev/s] of
    the propeller whose :attr:`~fuzzyship.propulsion.Propeller.kernel_params` are
    ``params`` (a writable copy: the same compiled trajectory as :func:`step_one`), for
    :meth:`SurgeModel.step_shaft_speed <fuzzyship.model.SurgeModel.step_shaft_speed>`
    where one step does not cover ``dt`` (:func:`one_shaft_step`). The nominal only, as
    there: a bound's margin under a shaft speed is the general path's proved one."""
    return _step_one(data, index, np.int64(0), unc, np.int64(FORCE_PROPELLER), shaft_speed,
                     params, dt, h0, rtol, atol, max_steps, u0, user)


@numba.njit(cache=True, inline="always")
def _step_one(data, index, line, unc, kind, p, params, dt, h0, rtol, atol, max_steps, u0,
              user):
    """The one body of :func:`step_one` and :func:`step_shaft_one`: the force ``kind``
    at the constant programme value ``p`` (a thrust, or a shaft speed with the
    propeller's ``params``)."""
    # one allocation carved into the kernel's arrays (beside step_one's empty stand-in
    # for a propeller's parameters): at a microsecond a call, each allocation counts
    buf = np.empty(5 + _NRES)
    times = buf[0:1]
    times[0] = 0.0
    values = buf[1:2].reshape((1, 1))
    values[0, 0] = p
    t_out = buf[2:4]
    t_out[0] = 0.0
    t_out[1] = dt
    dummy = buf[4:5]
    res = buf[5:]
    # typed, not literal, integers: the same compiled _trajectory as integrate_batch
    zero = np.int64(0)
    # a thrust programme's parameters are its times (unused); a propeller's its own
    prm = times if kind == FORCE_PROGRAMME else params
    for attempt in range(2):
        cap = min(max_steps, SETTLE_STEPS) if attempt == 0 else max_steps
        _trajectory(data, index, line, unc, kind, times, values, zero, prm, user,
                    times[:0], t_out, u0, h0, np.inf, rtol, atol, cap, np.int64(OUT_FINAL),
                    0.0, MARGIN_SAFETY, dummy, dummy, zero, zero, dummy, res)
        if res[6] != 1.0 or res[4] < np.inf:
            break
        # too many steps: settled at an equilibrium? (autonomous: then it stays there)
        u = res[0]
        d = 10.0 * (atol + rtol * abs(u))
        a = u - d
        b = u + d
        below, _ = _rate(kind, p, np.nan, prm, user, data, index, line, unc, 0.0, a,
                         zero)
        above, _ = _rate(kind, p, np.nan, prm, user, data, index, line, unc, 0.0, b,
                         zero)
        if below >= 0.0 and above <= 0.0:
            # [a, b] is invariant; the solution tends to the equilibrium in it: bisect
            for _ in range(60):
                mid = 0.5 * (a + b)
                if mid <= a or mid >= b:
                    break
                r, _ = _rate(kind, p, np.nan, prm, user, data, index, line, unc, 0.0,
                             mid, zero)
                if r > 0.0:
                    a = mid
                elif r < 0.0:
                    b = mid
                else:
                    a = b = mid
            # the line's own speed at dt lies between the equilibrium and the speed
            # reached, which is within the margin: the margin covers both
            settled = 0.5 * (a + b)
            res[1] += abs(u - settled)
            res[0] = settled
            res[6] = 0.0
            break
        if cap >= max_steps:
            break
    status = int(res[6])
    if status == 1 and res[4] < np.inf:
        # out of steps past an exit: what the line does beyond the range is an
        # extrapolation, and the solution is monotone, so the exit is the result
        status = 0
    speed = res[0]
    w = WIDENING[line]
    if w != 0.0 and res[1] > 0.0 and status == 0:  # a failure's speed is where it stopped
        speed = _outward(speed + w * res[1], w)
    return speed, status, res[4], res[5]


@numba.njit(cache=True)
def _step_element(i, data, index, lines, unc, thrust, dt, h0, rtol, atol, max_steps,
                  u0, out, exit_time, status, user):
    """Element ``i`` of :func:`step_many`; returns ``(left, failed)`` as 0 or 1."""
    line = lines[0] if lines.size == 1 else lines[i]
    row = unc[0, line] if unc.shape[0] == 1 else unc[i, line]
    f = thrust[0] if thrust.size == 1 else thrust[i]
    speed = one_step(data, index, line, row, f, dt, h0, rtol, atol, u0[i], user)
    code = 0
    t_exit = np.inf
    if speed != speed:
        speed, code, t_exit, _ = step_one(data, index, line, row, f, dt, h0, rtol, atol,
                                          max_steps, u0[i], user)
    # the range the line holds on; within the exit tolerance a final speed is at its end
    lo = data[0] + row[U_SHIFT]
    hi = data[1] + row[U_SHIFT]
    out[i] = min(max(speed, lo), hi)
    exit_time[i] = t_exit
    status[i] = code
    return (1 if t_exit < np.inf else 0), (1 if code != 0 else 0)


@numba.njit(cache=True)
def step_many(data, index, lines, unc, thrust, dt, h0, rtol, atol, max_steps, u0, out,
              exit_time, status, user):
    """:func:`step_one` over the elements of ``u0``, serially.

    ``lines`` (int64) and ``thrust`` hold one value or one per element; ``unc`` holds the
    three lines' parameter rows once, ``(1, 3, U_FIELDS)``, or per element,
    ``(n, 3, U_FIELDS)``, and element ``i`` uses its line's row. Fills, per element,
    ``out`` (the final speed [m/s], clipped to the line's range ``[lo, hi] + U_SHIFT``:
    past an exit that is the speed held at the end it crossed), ``exit_time`` (the
    first exit's time [s] from the start of the step, ``inf`` if none) and ``status``
    (int64, :data:`STATUS`). Returns how many elements left the range and how many
    failed (a non-zero status).
    """
    left = 0
    failed = 0
    for i in range(u0.size):
        a, b = _step_element(np.int64(i), data, index, lines, unc, thrust, dt, h0,
                             rtol, atol, max_steps, u0, out, exit_time, status, user)
        left += a
        failed += b
    return left, failed


@numba.njit(cache=True, parallel=True)
def step_many_parallel(data, index, lines, unc, thrust, dt, h0, rtol, atol, max_steps,
                       u0, out, exit_time, status, user):
    """:func:`step_many` with the elements spread over threads (``numba.prange``): the
    same results, element for element; worth its start-up cost from about
    :data:`PARALLEL_STEP_MIN` elements on."""
    left = 0
    failed = 0
    for i in numba.prange(u0.size):
        a, b = _step_element(np.int64(i), data, index, lines, unc, thrust, dt, h0,
                             rtol, atol, max_steps, u0, out, exit_time, status, user)
        left += a
        failed += b
    return left, failed


# -- Python callables: all trajectories one step at a time --------------------------------


# The three kernels called for every trajectory on every step come in two compiled
# variants from one body: serial, and in parallel (numba.prange over the active
# trajectories) from PARALLEL_STEP_MIN of them, below which starting the threads, on
# each of the seven or so calls per step, costs more than the second core gains. (A
# function per trajectory, called from both, would be one home too, but a numba call
# with some thirty-five array arguments cost 4-8 times the body.)


def _lockstep_stage_kernel(parallel):
    """:func:`_lockstep_stage`, compiled serial or in parallel."""
    loop = numba.prange if parallel else range

    @numba.njit(cache=True, parallel=parallel)
    def lockstep_stage(active, u, h, t, ks, stage, t_stage, u_stage, stops, istop, hit,
                       target):
        """Times and speeds at which ``stage`` evaluates, for the active trajectories.

        One-sided at a stop (a user callable may jump there): a first stage at a stop is
        evaluated just after it, a stage at the end of a step that ends at one just
        before.
        """
        for q in loop(active.size):
            e = active[q]
            if stage == 0:
                t_stage[e] = t[e]
                if istop[e] > 0 and stops[istop[e] - 1] == t[e]:
                    t_stage[e] = np.nextafter(t[e], np.inf)
                u_stage[e] = u[e]
            else:
                t_stage[e] = t[e] + _C[stage] * h[e]
                if hit[e] and t_stage[e] >= target[e]:
                    t_stage[e] = np.nextafter(target[e], -np.inf)
                u_stage[e] = _stage_speed(u[e], h[e], ks[e], stage)

    return lockstep_stage


def _lockstep_derivs_kernel(parallel):
    """:func:`_lockstep_derivs`, compiled serial or in parallel."""
    loop = numba.prange if parallel else range

    @numba.njit(cache=True, parallel=parallel)
    def lockstep_derivs(data, index, unc_of, lines, active, force, u_stage, ks, stage,
                        hints):
        """Stage ``stage``'s rates of the active trajectories under ``force`` [N], into
        ``ks[:, stage]``; True if any of their forces is not finite."""
        bad = 0
        for q in loop(active.size):
            e = active[q]
            f = force[e]
            if not np.isfinite(f):
                bad += 1
            ue = unc_of[e]
            x, hints[e] = blend_value(data, index, lines[e], u_stage[e] - ue[U_SHIFT],
                                      hints[e])
            ks[e, stage] = _acceleration(ue, f, x)
        return bad > 0

    return lockstep_derivs


_lockstep_stage = _lockstep_stage_kernel(False)
_lockstep_stage_parallel = _lockstep_stage_kernel(True)
_lockstep_derivs = _lockstep_derivs_kernel(False)
_lockstep_derivs_parallel = _lockstep_derivs_kernel(True)


@numba.njit(cache=True)
def _lockstep_prepare(active, t, h, stops, istop, t_end, hit, target, max_step):
    """Cap each active trajectory's trial step at ``max_step`` and snap it to its next
    stop."""
    for e in active:
        h[e] = min(h[e], max_step)
        t_stop = t_end
        if istop[e] < stops.size and stops[istop[e]] < t_end:
            t_stop = stops[istop[e]]
        if t[e] + h[e] * (1.0 + 1e-9) >= t_stop - 1e-15 * abs(t_stop):
            h[e] = t_stop - t[e]
            hit[e] = True
            target[e] = t_stop
        else:
            hit[e] = False
            target[e] = t[e] + h[e]


#: What became of a trajectory's step in the lockstep (:func:`_lockstep_accept`).
_KEPT, _GRABBED, _DROPPED = 0, 1, 2


def _lockstep_accept_kernel(parallel):
    """:func:`_lockstep_accept`, compiled serial or in parallel."""
    loop = numba.prange if parallel else range

    @numba.njit(cache=True, parallel=parallel)
    def lockstep_accept(data, index, unc_of, active, t, u, h, h_free, ks, stops, istop, t_out,
                        jnext, acc, rtol, atol, safety, widens, margin_ops, mode, out, first,
                        margin, res, rows, t_end, hit, target, steps, max_steps, hold, held,
                        hh, hh_min, flips, t_flips, h_floor, max_step, coefs):
        """Accept or reject each active trajectory's step; return those still running
        free, and those that have just left their range and are to be held at its end
        (``hold`` 1; ``held`` is then +1 or -1 for them, and ``hh``, ``hh_min`` their
        sampling step). ``coefs`` holds a row of scratch per trajectory.

        Trajectories that pass a programme corner need a fresh first stage: they are
        flagged by ``hit`` and their ``ks[0]`` is recomputed by the caller.
        """
        kinks = data[index[2]:index[2] + index[1]]
        fate = np.empty(active.size, dtype=np.int64)
        for q in loop(active.size):
            e = active[q]
            coef = coefs[e]
            shift = unc_of[e, U_SHIFT]
            lo = data[0] + shift
            hi = data[1] + shift
            tol = 1e-12 * max(1.0, abs(lo), abs(hi))
            steps[e] += 1
            r = res[e]
            ke = ks[e]
            u_new = u[e] + h[e] * (_A[6, 0] * ke[0] + _A[6, 2] * ke[2] + _A[6, 3] * ke[3]
                                   + _A[6, 4] * ke[4] + _A[6, 5] * ke[5])
            # a failure (STATUS): non-finite, too many steps, chattering
            failed = 2.0 if not (np.isfinite(u_new) and np.isfinite(ke[6])) else 0.0
            if failed == 0.0 and steps[e] > max_steps:
                failed = 1.0
            if failed == 0.0:
                thr = CHATTER_RATE * data[8] * max(1.0, abs(lo), abs(hi)) / unc_of[e, U_MPOS]
                if h[e] < h_floor and _flips(ke, thr):  # counted as in _trajectory
                    if flips[e] == 0 or t[e] - t_flips[e] > CHATTER_STEPS * h_floor:
                        flips[e] = 0
                        t_flips[e] = t[e]
                    flips[e] += 1
                    if flips[e] >= CHATTER_STEPS:
                        failed = 3.0
            if failed != 0.0:
                r[6] = failed
                r[8] = t[e]
                r[9] = u[e]
                fate[q] = _DROPPED
                continue
            err = _error(h[e], ke)
            ratio = err / (atol + rtol * max(abs(u[e]), abs(u_new)))
            cut = _kink_fraction(kinks, u[e] - shift, u_new - shift)
            h_next, h_free[e] = _step_sizes(h[e], ratio, cut, h_free[e], max_step)
            passed = False
            grabbed = False
            if ratio <= 1.0 and cut >= 1.0:
                t_new = target[e]
                if mode == OUT_ALL:
                    out_row = out[rows[e, 0], rows[e, 1]]
                    marg_row = first[rows[e, 1]] if margin_ops[e] == 1 else margin[rows[e, 1]]
                else:
                    out_row = out[0, 0]
                    marg_row = margin[0]
                # with hold, a step that leaves is cut where it crosses the end (x of it)
                grabbed = hold != 0 and (u_new > hi + tol or u_new < lo - tol)
                x = 1.0
                u_end = u_new
                if mode != OUT_FINAL or grabbed:
                    _dense_coefficients(u[e], u_new, h[e], ke, coef)
                if grabbed:
                    held[e] = 1 if u_new > hi else -1
                    u_end = hi if held[e] > 0 else lo
                    x = _crossing_fraction(u[e], u_end, held[e], coef)
                    if x < 1.0:
                        t_new = t[e] + x * h[e]
                if mode != OUT_FINAL:
                    jnext[e] = _outputs(t_out, jnext[e], t[e], h[e], t_new, u[e], u_end, ke,
                                        acc[e], err, safety, widens[e], mode, out_row, marg_row,
                                        margin_ops[e], r, lo, hi, tol, coef, 0.0, 1.0)
                    _interior_extrema(u[e], u_new, h[e], ke, coef, acc[e], err, safety, r, x, 0.0,
                                      1.0)
                acc[e] += err
                if grabbed:
                    if t_new < r[4]:
                        r[4] = t_new
                        r[5] = u_new
                else:
                    _note_exit(r, lo, hi, tol, t[e], h[e], u[e], u_new,
                               u_new + widens[e] * safety * acc[e])
                _track(r, u_end, safety * acc[e])
                u_start = u[e]
                u[e] = u_end
                t[e] = t_new
                if hit[e] and x >= 1.0:
                    while istop[e] < stops.size and stops[istop[e]] <= t[e]:
                        istop[e] += 1
                    passed = not grabbed
                if grabbed:
                    hh[e] = min(h_next, max_step)
                    hh_min[e] = hh[e]
                elif not hit[e]:
                    h_next = _aimed_step(kinks, shift, hold, lo, hi, u_start, u_end, ke[0],
                                         ke[6], h_next)
                    ke[0] = ke[6]
            hit[e] = passed
            h[e] = h_next
            if t[e] < t_end:
                fate[q] = _GRABBED if grabbed else _KEPT
            else:
                fate[q] = _DROPPED
                r[0] = u[e]
                r[7] = steps[e]
        return _lockstep_split(active, fate)

    return lockstep_accept


@numba.njit(cache=True)
def _lockstep_split(active, fate):
    """``active`` by fate: (kept, grabbed), each in the order of ``active``."""
    keep = np.empty(active.size, dtype=np.int64)
    grab = np.empty(active.size, dtype=np.int64)
    nk = 0
    ng = 0
    for q in range(active.size):
        if fate[q] == _KEPT:
            keep[nk] = active[q]
            nk += 1
        elif fate[q] == _GRABBED:
            grab[ng] = active[q]
            ng += 1
    return keep[:nk], grab[:ng]


_lockstep_accept = _lockstep_accept_kernel(False)
_lockstep_accept_parallel = _lockstep_accept_kernel(True)


@numba.njit(cache=True)
def _lockstep_hold_targets(holding, t, hh, stops, istop, t_end, t_b):
    """The end ``t_b`` of each held trajectory's next sample of its rate: ``hh`` on, or
    its next stop if that comes first."""
    for e in holding:
        t_stop = t_end
        if istop[e] < stops.size and stops[istop[e]] < t_end:
            t_stop = stops[istop[e]]
        hit = t[e] + hh[e] * (1.0 + 1e-9) >= t_stop - 1e-15 * abs(t_stop)
        t_b[e] = t_stop if hit else t[e] + hh[e]


@numba.njit(cache=True)
def _lockstep_hold_advance(data, unc_of, holding, t, u, t_b, r_b, r_held, held, hh, hh_min, h,
                           stops, istop, t_out, jnext, acc, safety, widens, margin_ops, mode,
                           out, first, margin, res, rows, t_end, steps, max_steps, max_step):
    """Advance each held trajectory to ``t_b`` (still held there, or released there when
    ``r_b``, its rate at ``t_b``, points inward); return those still held and those
    released (their first stage is to be recomputed by the caller)."""
    keep = np.empty(holding.size, dtype=np.int64)
    free = np.empty(holding.size, dtype=np.int64)
    nk = 0
    nf = 0
    for e in holding:
        steps[e] += 1
        r = res[e]
        if r[6] != 0.0:  # the callable failed at the end
            continue
        if steps[e] > max_steps:
            r[6] = 1.0
            r[8] = t[e]
            r[9] = u[e]
            continue
        shift = unc_of[e, U_SHIFT]
        lo = data[0] + shift
        hi = data[1] + shift
        tol = 1e-12 * max(1.0, abs(lo), abs(hi))
        if mode != OUT_FINAL:
            if mode == OUT_ALL:
                out_row = out[rows[e, 0], rows[e, 1]]
                marg_row = first[rows[e, 1]] if margin_ops[e] == 1 else margin[rows[e, 1]]
            else:
                out_row = out[0, 0]
                marg_row = margin[0]
            jnext[e] = _held_outputs(t_out, jnext[e], t_b[e], u[e], safety * acc[e],
                                     widens[e], mode, out_row, marg_row, margin_ops[e], r, lo,
                                     hi, tol)
        t[e] = t_b[e]
        while istop[e] < stops.size and stops[istop[e]] <= t[e]:
            istop[e] += 1
        if held[e] * r_b[e] < 0.0:
            held[e] = 0
            h[e] = hh_min[e]
            if t[e] < t_end:
                free[nf] = e
                nf += 1
                continue
        else:
            hh[e] = min(_next_hold_step(hh[e], hh_min[e], r_held[e], r_b[e]), max_step)
            r_held[e] = r_b[e]
            if t[e] < t_end:
                keep[nk] = e
                nk += 1
                continue
        r[0] = u[e]
        r[7] = steps[e]
    return keep[:nk], free[:nf]


def integrate_lockstep(data, index, unc, lines, widens, margin_ops, force, stops, t_out,
                       u0, h0, rtol, atol, max_steps, mode, safety, out, margin, res, hold=0,
                       max_step=np.inf, stop_at_exit=False):
    """:func:`integrate_batch` for a force given as a Python callable.

    ``force(t, u, members)`` returns the force [N] of every trajectory, shape
    ``(lines * n,)``, at times ``t`` and speeds ``u`` of that shape; only the entries in
    ``members`` are used (the others hold finished trajectories' last values). Every
    trajectory keeps its own clock;
    the loop advances all of them one step at a time, calling ``force`` once per
    stage for all the active ones together. ``res`` is ``(lines * n, fields)``.

    With ``hold`` 1 a trajectory that leaves its range is held at the end it crossed, as
    in :func:`_trajectory`: each loop also samples the rate of the held ones at their
    ends (one more call), and bisects, all together, for the times at which it turns
    back inward (one call per bisection step).

    With ``stop_at_exit`` (and ``hold`` 1) a trajectory ends where it first leaves its
    range instead: its final value is the end it crossed, and later outputs are NaN.
    The paper's bounding solutions (:mod:`fuzzyship.bounds`) want just that crossing.

    No step is longer than ``max_step`` [s]; the callable is evaluated one-sided at every
    stop (:func:`_lockstep_stage`), and chattering is stopped as in :func:`_trajectory`.
    """
    n = u0.size
    max_step = float(max_step)
    k = lines.size
    size = k * n
    line_of = np.repeat(lines, n)
    scenario_of = np.tile(np.arange(n), k)
    unc_of = np.ascontiguousarray(unc[0 if unc.shape[0] == 1 else scenario_of, line_of])
    widen_of = np.repeat(widens, n).astype(float)
    op_of = np.repeat(margin_ops, n)
    first = np.zeros((n, t_out.size if mode == OUT_ALL else 1))
    rows = np.stack([np.repeat(np.arange(k), n), np.tile(np.arange(n), k)], axis=1)
    u = np.tile(u0, k).astype(float)
    t = np.full(size, float(t_out[0]))
    t_end = float(t_out[-1])
    h = np.full(size, min(h0, t_end - t_out[0], max_step))
    h_free = h.copy()  # the step size the error control wants, before a stop or kink cut it
    flips = np.zeros(size, dtype=np.int64)
    t_flips = np.zeros(size)
    h_floor = (t_end - float(t_out[0])) / max_steps
    ks = np.zeros((size, 7))  # one contiguous row of stage derivatives per trajectory
    hints = np.zeros(size, dtype=np.int64)
    acc = np.zeros(size)
    steps = np.zeros(size, dtype=np.int64)
    jnext = np.ones(size, dtype=np.int64)
    istop = np.searchsorted(stops, t, side="right").astype(np.int64)
    hit = np.zeros(size, dtype=bool)
    target = np.zeros(size)
    # held at an end (+1 hi, -1 lo, 0 free), the rate there, its sampling step
    hold = np.int64(1 if hold else 0)
    held = np.zeros(size, dtype=np.int64)
    r_held = np.zeros(size)
    hh = np.zeros(size)
    hh_min = np.zeros(size)
    t_b = np.zeros(size)
    r_b = np.zeros(size)
    kh = np.zeros((size, 7))
    res[:, 0] = u
    res[:, 1] = 0.0
    res[:, 2] = u
    res[:, 3] = u
    res[:, 4] = np.inf
    res[:, 5] = 0.0
    res[:, 6] = 0.0
    res[:, 7] = 0.0
    res[:, 8] = np.inf
    res[:, 9] = 0.0
    res[:, 10] = 0.0
    res[:, 11] = 0.0  # a Python callable's margin is not proved: nothing is retried
    if mode == OUT_ALL:
        out[:, :, 0] = u0
        margin[:] = 0.0
    # stage times and speeds of every trajectory; finished ones keep their last values,
    # so the callable always sees full arrays
    t_stage = t.copy()
    u_stage = u.copy()
    active = np.arange(size, dtype=np.int64) if t_end > t_out[0] else np.empty(0, np.int64)
    fresh = active
    holding = np.empty(0, np.int64)

    coefs = np.empty((size, 8))  # each trajectory's dense-output scratch

    def stage_at(members, stage):
        many = members.size >= PARALLEL_STEP_MIN
        kernel = _lockstep_stage_parallel if many else _lockstep_stage
        kernel(members, u, h, t, ks, stage, t_stage, u_stage, stops, istop, hit, target)

    def rates(members, f, into, stage):
        many = members.size >= PARALLEL_STEP_MIN
        kernel = _lockstep_derivs_parallel if many else _lockstep_derivs
        return kernel(data, index, unc_of, line_of, members, f, u_stage, into, stage, hints)

    def derivs(members, stage):
        f = force(t_stage, u_stage, members)
        if rates(members, f, ks, stage):
            bad = members[~np.isfinite(f[members])]
            res[bad, 6] = 2.0
            return members[np.isfinite(f[members])]
        return members

    def rates_at_end(members, times):
        # the rate of held trajectories at their end (u) at the given times
        t_stage[members] = times
        u_stage[members] = u[members]
        f = force(t_stage, u_stage, members)
        if rates(members, f, kh, 0):
            res[members[~np.isfinite(f[members])], 6] = 2.0
        return kh[members, 0]

    def release_times(members):
        # bisect [t, t_b] for the first time the rate points inward (it does at t_b)
        t_a, t_z, r_z = t[members].copy(), t_b[members].copy(), r_b[members].copy()
        for _ in range(100):
            t_m = 0.5 * (t_a + t_z)
            moving = np.flatnonzero((t_m > t_a) & (t_m < t_z))
            if not moving.size:
                break
            r_m = rates_at_end(members[moving], t_m[moving])
            inward = held[members[moving]] * r_m < 0.0
            turned, stay = moving[inward], moving[~inward]
            t_z[turned] = t_m[turned]
            r_z[turned] = r_m[inward]
            t_a[stay] = t_m[stay]
        t_b[members] = t_z
        r_b[members] = r_z

    while active.size or holding.size:
        released = np.empty(0, np.int64)
        if active.size:
            if fresh.size:  # first stage at the start or just past a corner or a hold
                stage_at(fresh, 0)
                ok = derivs(fresh, 0)
                if ok.size != fresh.size:
                    active = np.setdiff1d(active, np.setdiff1d(fresh, ok))
            _lockstep_prepare(active, t, h, stops, istop, t_end, hit, target, max_step)
            for s in range(1, 7):
                stage_at(active, s)
                ok = derivs(active, s)
                if ok.size != active.size:
                    active = ok
            many = active.size >= PARALLEL_STEP_MIN
            accept = _lockstep_accept_parallel if many else _lockstep_accept
            active, grabbed = accept(
                data, index, unc_of, active, t, u, h, h_free, ks, stops, istop, t_out, jnext, acc,
                rtol, atol, safety, widen_of, op_of, mode, out, first, margin, res, rows, t_end,
                hit, target, steps, max_steps, hold, held, hh, hh_min, flips, t_flips, h_floor,
                max_step,
                coefs)
            fresh = active[hit[active]]
            if grabbed.size and stop_at_exit:
                res[grabbed, 0] = u[grabbed]
                res[grabbed, 7] = steps[grabbed]
                if mode == OUT_ALL:
                    for e in grabbed:
                        out[rows[e, 0], rows[e, 1], jnext[e]:] = np.nan
            elif grabbed.size:
                r = rates_at_end(grabbed, t[grabbed])
                inward = held[grabbed] * r < 0.0
                released = grabbed[inward & (res[grabbed, 6] == 0.0)]
                held[released] = 0  # already pointing back in: free from the end
                stay = grabbed[~inward & (res[grabbed, 6] == 0.0)]
                r_held[stay] = r[~inward & (res[grabbed, 6] == 0.0)]
                holding = np.concatenate([holding, stay])
        if holding.size:
            _lockstep_hold_targets(holding, t, hh, stops, istop, t_end, t_b)
            r_b[holding] = rates_at_end(holding, t_b[holding])
            turning = holding[held[holding] * r_b[holding] < 0.0]
            if turning.size:
                release_times(turning)
            holding, freed = _lockstep_hold_advance(
                data, unc_of, holding, t, u, t_b, r_b, r_held, held, hh, hh_min, h, stops,
                istop, t_out, jnext, acc, safety, widen_of, op_of, mode, out, first, margin,
                res, rows, t_end, steps, max_steps, max_step)
            released = np.concatenate([released, freed])
        if released.size:
            active = np.concatenate([active, released])
            fresh = np.concatenate([fresh, released])
    if mode == OUT_ALL:
        _widen_all(data, widens, margin_ops, lines, unc, out, first, margin)
    return res


@numba.njit(cache=True)
def _widen_all(data, widens, margin_ops, lines, unc, out, first, margin):
    for i in range(margin.shape[0]):
        urow = unc[0] if unc.shape[0] == 1 else unc[i]
        _widen(data, widens, margin_ops, lines, urow, out[:, i], first[i], margin[i])
