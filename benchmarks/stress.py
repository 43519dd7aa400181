"""Stress test of the guaranteed speed bounds: many random models, thrusts and starts.

Run as ``python benchmarks/stress.py --cases 10000`` (not collected by pytest). Every
case is one scenario of a random :class:`~fuzzyship.model.SurgeModel`:

* curve: power law (exponent 1.2-3.5), odd cubic polynomial, or a PCHIP table with
  humps (near-flat stretches) and inflections; a third of the ranges go astern
  (speed range across zero);
* regimes: 1-4 overlapping ``trapmf``/``trimf`` shapes (no gaps), or ``gaussmf``
  shapes, or a trapezoid chain with an extra ``gaussmf`` on top; random tolerance;
* thrust: per-scenario constants (random, or "touch": steady speeds where a blended
  bound nearly touches R, the tightest enclosure), sampled programmes ``(n, len(t))``, callables of
  time, a saturated proportional speed controller ``f(t, u)`` (state feedback), and a
  propeller driven by ``shaft_speed=`` (class "rpm"; thrust falls with speed: feedback
  again);
* the compiled input paths: a :class:`~fuzzyship.programme.Programme` with one row of
  corners per scenario, true jumps (repeated times) and short pulses, between 2-12
  output times ("programme"); fixed ``numba.njit`` laws ``f(t, u)`` on models scaled to
  a range ending at 1 m/s with R(1 m/s) = 1 N, smoothly saturated ("njit") or clipped
  ("njit-clip"); :class:`~fuzzyship.controllers.SpeedFeedback` with constant limits that
  may bind and a constant or per-scenario Programme reference ("feedback"), or with
  the propeller's limits, ``PropellerLimits``, which move with the speed
  ("feedback-propeller"); and
  ``outputs="summary"`` / ``"final"`` runs over two output times, checked against the
  exact final value, minimum and maximum, for held programmes (steps, jumps, pulses:
  "summary") and for programmes with ramps ("summary-ramp");
* interval parameters (:class:`~fuzzyship.uncertainty.Uncertainty`, docs/uncertainty.md):
  random sub-intervals of the resistance factor in (0.5, 1.5), the mass within 20 % of
  the model's, a force within 20 % of R(hi), a current within 20 % of the range (both
  signs on astern ranges, else <= 0), wake fraction and thrust deduction in [0, 0.4],
  with the constant, sampled, timed, controller, rpm and Programme thrusts
  ("uncertain") or SpeedFeedback ("uncertain-feedback"). Each scenario checks six
  members: the two worst corners of the box, a random corner, a random interior
  constant, and smooth and switching histories of the force and the current (the
  reference restarts at the switch times). The report adds, per class, the median and
  the maximum over scenarios of the band at the final time (upper - lower) divided by
  the spread of the checked members' exact final speeds;
* the edge classes of issue 13 (tests/test_guarantee_edges.py, docs/margin.md §7), each
  checked against a tighter reference (rtol 1e-12): callables that change between 2-6
  output times (3-11 for the njit "fast" law), half of them vectorised Python with
  per-scenario times and levels, half fixed ``numba.njit`` laws on unit models over
  10 s: thrust levels that jump 1-4 times (njit: 3) ("jump"), a pulse of 1e-4 to 3e-2 of
  the span ("pulse"), and a fast periodic thrust with whole periods (1e-2 to 0.3 time
  constants) between outputs, so that the outputs alias it ("fast"). "jump" and "pulse"
  declare their times as ``breakpoints=``, "fast" declares ``max_step=`` of 1/16 period;
  the "-bare" variants declare nothing. A ``CallableResistance`` ``c u|u|^(e-1)`` plus a
  smooth step of 5-30 % of R(hi) over 1e-3 to 1e-2 of the range, with its
  ``derivative_bound=`` ("narrow") or without ("narrow-bare", whose model must not be
  ``certified``); tables with a third to a half of their increments near-flat (1e-6 to
  1e-3 of c*u|u|, "flat-table"); and near-linear resistance (power laws with exponent
  1-1.06, or linear plus a tiny quadratic term, "near-linear"), where the proved margin
  matters. The curve classes run Programmes with jumps and pulses on
  ``trapmf``/``trimf`` regimes, so their results may claim rigour. Every class but the
  "-bare" ones expects 0 violations; in a "-bare" class a violation is reported, and it
  is a failure only when the result claims rigour (``result.rigorous``: never for a
  callable, docs/margin.md §7). A "-bare" batch that ``simulate`` refuses (its bounds
  crossed: an undeclared pulse seen by one bound's steps and not the other's) is
  reported too: the run said it bounds nothing. A refused batch of any other class is a
  failure. The report adds, per class, the largest excess [m/s] of
  the exact speed outside the bounds and the results that claim rigour.

Scenarios of one model run as one vectorised ``simulate`` call (``u0`` of shape
``(n,)``). Programmes keep the *true* speed inside the range (thrust stays between
``R(low)`` and ``R(high)`` at the range ends), so the exact solution always exists;
a *bound* may still leave the range, which ``simulate`` reports (domain exits) and
where nothing is checked.

The exact speed comes from an independent ``scipy.integrate.solve_ivp`` (DOP853) on
``model.curve``: all scenarios of a model form one decoupled system, solved with
``rtol = 1e-10/sqrt(n)`` so that each scenario meets ``rtol 1e-10`` even though
solve_ivp controls the RMS of the error over the components, and restarted at the
corners of sampled programmes and Programmes (stepping through a corner costs accuracy:
400 corners cost DOP853 about 1e-8 m/s in a measured case), each piece evaluating the
programme one-sided (on the segment in force at the piece's midpoint), so that a jump is
never straddled. For the summary classes the exact speed is evaluated on a grid of 400
times plus every corner, and its extremes over those points bound the exact extremes
from inside; the checked values are the summary's minimum (lower), maximum (upper) and
the final values (of ``"summary"`` and ``"final"``). A point is *checked*
where ``result.valid``; it is a *violation* when ``lower - slack > exact`` or
``exact > upper + slack`` with ``slack = 1e-9 * max(1, |u|)``, ten times the
reference's own tolerance. The worst margin is ``min(exact - lower, upper - exact)``
over all checked points (negative would be a violation before slack).

The *nominal* line is checked too: it must lie between the bounds (exactly, no slack)
wherever ``result.valid``. The bounds guarantee the true ship, not the nominal, which is
the Takagi-Sugeno midline; it lies between them only where the comparison principle
orders the three lines' right-hand sides. That holds without interval parameters and
with intervals of the factor, the mass, the force, the wake fraction and the thrust
deduction, but not under a current interval of positive width
(:attr:`~fuzzyship.uncertainty.Uncertainty.encloses_nominal`): the nominal's line then
acts on ``u - c_mid``, the bounds' on ``u - c_hi`` and ``u - c_lo``, and a blended line
that decreases (a steep membership ramp from a tight rule to a loose one) lets the
nominal leave the bounds while every member stays inside (batch seed 1384942308:
0.43 mm/s). Such a batch is reported with its largest nominal excess, not failed; a
nominal outside the bounds anywhere else is a failure, as is every violation of a member.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import multiprocessing
import os
import time
import warnings

import numba
import numpy as np
from scipy.integrate import solve_ivp

from fuzzyship.controllers import PropellerLimits, SpeedFeedback
from fuzzyship.curves import (
    CallableResistance,
    PolynomialResistance,
    PowerLaw,
    TabulatedResistance,
)
from fuzzyship.errors import DomainWarning, ParameterError
from fuzzyship.linearize import linearize
from fuzzyship.membership import Membership
from fuzzyship.model import Regime, SurgeModel
from fuzzyship.programme import Programme as Corners
from fuzzyship.propulsion import Propeller
from fuzzyship.uncertainty import Uncertainty

REF_RTOL = 1e-10
SLACK = 1e-9
PROGRAMMES = ("constant", "touch", "samples", "time", "controller", "rpm", "programme",
              "njit", "njit-clip", "feedback", "summary", "summary-ramp", "uncertain",
              "uncertain-feedback", "jump", "jump-bare", "pulse", "pulse-bare", "fast",
              "fast-bare", "narrow", "narrow-bare", "flat-table", "near-linear")
#: Every class the command line draws from. Classes added later come after
#: :data:`PROGRAMMES`, which :func:`run_batch` draws from by default, so that a seed of
#: the tests and of the docs still gives its batch.
ALL_CLASSES = PROGRAMMES + ("feedback-propeller", "uncertain-feedback-propeller")
#: Classes run on a unit model (range ending at 1 m/s, R(1 m/s) = 1 N): the fixed njit laws.
UNIT = ("njit", "njit-clip")
SUMMARY = ("summary", "summary-ramp")
#: Classes with interval parameters: their thrusts, and the members checked per scenario.
UNCERTAIN = {"uncertain": ("constant", "samples", "time", "controller", "rpm", "programme"),
             "uncertain-feedback": ("feedback",),
             "uncertain-feedback-propeller": ("feedback-propeller",)}
#: The built-in feedback law's classes: constant limits, or the propeller's (PropellerLimits).
FEEDBACK = ("feedback", "feedback-propeller")
#: The edge classes of issue 13: callables between outputs (jumps, pulses, fast periodic
#: thrust) with their ``breakpoints=`` / ``max_step=`` declared or not ("-bare"), a
#: CallableResistance with a narrow feature with ``derivative_bound=`` or not, tables with
#: near-flat stretches and near-linear resistance under Programmes.
CALLABLE = ("jump", "jump-bare", "pulse", "pulse-bare", "fast", "fast-bare")
#: Classes that declare nothing the engine would need: a violation there is reported, and
#: it is a failure only when the result claims rigour (``result.rigorous``).
BARE = ("jump-bare", "pulse-bare", "fast-bare", "narrow-bare")
#: Edge classes driven by a Programme on a special curve.
CURVED = ("narrow", "narrow-bare", "flat-table", "near-linear")
#: The references of the edge classes are tighter than the others'.
EDGE_RTOL = 1e-12
MEMBERS = ("low corner", "high corner", "random corner", "interior", "smooth", "switching")


# -- fixed compiled laws (njit functions compile once per function and process) ------------


@numba.njit(cache=True)
def njit_smooth(t, u):
    """Smoothly saturated P control to a surging set point near 0.6 m/s, for a unit
    model: about 1 N below 0.4 m/s and below 0 N at 1 m/s."""
    return 0.45 + 0.6 * math.tanh(10.0 * (0.6 - u) + 0.5 * math.sin(0.7 * t))


@numba.njit(cache=True)
def njit_clip(t, u):
    """The same law clipped to [-0.2, 1] N: a kink in T(u) where it saturates."""
    return min(max(0.5 + 0.4 * math.sin(0.7 * t) + 5.0 * (0.6 - u), -0.2), 1.0)


LAWS = {"njit": njit_smooth, "njit-clip": njit_clip}

#: Fixed times [s] of the njit edge laws (their unit models run on t in [0, NJIT_END]).
NJIT_END = 10.0
NJIT_JUMPS = (1.3, 3.7, 6.1)
NJIT_PULSE = (4.0, 4.05)
NJIT_PERIOD = 0.25


@numba.njit(cache=True)
def njit_jump(t, u):
    """Thrust levels that jump at 1.3, 3.7 and 6.1 s, with mild speed feedback (unit model)."""
    a = 0.3 if t < 1.3 else (0.9 if t < 3.7 else (0.45 if t < 6.1 else 0.8))
    return a + 1.0 * (0.6 - u)


@numba.njit(cache=True)
def njit_pulse(t, u):
    """0.45 N more for 0.05 s from 4 s, with mild speed feedback (unit model)."""
    return 0.5 + (0.45 if 4.0 <= t < 4.05 else 0.0) + 1.0 * (0.6 - u)


@numba.njit(cache=True)
def njit_fast(t, u):
    """A 0.25 s period: aliased by every output grid of whole multiples of it."""
    return 0.5 + 0.4 * math.cos(2 * math.pi * t / 0.25) + 1.0 * (0.6 - u)


EDGE_LAWS = {"jump": njit_jump, "pulse": njit_pulse, "fast": njit_fast}


# -- random models ------------------------------------------------------------------


def random_curve(rng, lo, hi):
    kind = rng.choice(["power", "polynomial", "table"], p=[0.4, 0.2, 0.4])
    if kind == "power":
        return PowerLaw(10 ** rng.uniform(0, 4), rng.uniform(1.2, 3.5))
    if kind == "polynomial":
        c = 10 ** rng.uniform(-1, 2, size=3) * (rng.random(3) < 0.8)
        c[rng.integers(3)] = 10 ** rng.uniform(-1, 2)  # at least one term
        return PolynomialResistance(tuple(c))
    # a table on exactly [lo, hi]: increments of c*u|u| scaled by random factors make
    # humps (nearly flat stretches) and inflections in the PCHIP interpolant
    k = int(rng.integers(6, 13))
    inner = np.sort(rng.uniform(lo, hi, k - 2))
    speed = np.unique(np.concatenate([[lo], inner, [hi]]))
    base = 10 ** rng.uniform(0, 3) * speed * np.abs(speed)
    steps = np.diff(base) * np.exp(rng.uniform(-2.5, 1.0, len(speed) - 1))
    steps = np.maximum(steps, 1e-6 * np.max(steps))
    force = np.concatenate([[0.0], np.cumsum(steps)])
    force -= np.interp(0.0, speed, force) if lo < 0 else 0.0
    return TabulatedResistance(speed, force)


def _chain(rng, lo, hi, k):
    """``k`` trapezoids/triangles with overlapping ramps between neighbours."""
    w = hi - lo
    cuts = np.sort(rng.uniform(lo + 0.1 * w, hi - 0.1 * w, k - 1))
    edges = np.concatenate([[lo], cuts, [hi]])
    ramps = []  # (fall of the left regime, rise of the right one)
    for i, x in enumerate(cuts):
        room = 0.45 * min(x - edges[i], edges[i + 2] - x)
        v = np.sort(x + rng.uniform(-room, room, 4))
        if len(np.unique(v)) < 4:
            v = x + room * np.array([-0.9, -0.3, 0.3, 0.9])
        pairs = [((v[0], v[2]), (v[1], v[3])), ((v[1], v[3]), (v[0], v[2])),
                 ((v[0], v[3]), (v[1], v[2])), ((v[1], v[2]), (v[0], v[3]))]
        ramps.append(pairs[int(rng.integers(4))])
    out = []
    for i in range(k):
        a, b = (lo, lo) if i == 0 else ramps[i - 1][1]
        c, d = (hi, hi) if i == k - 1 else ramps[i][0]
        if 0 < i < k - 1 and rng.random() < 0.5 and b < c:
            out.append(Membership("trimf", (a, 0.5 * (b + c), d)))
        else:
            out.append(Membership("trapmf", (a, b, c, d)))
    return out


def random_memberships(rng, lo, hi):
    k = int(rng.integers(1, 5))
    style = rng.choice(["chain", "gauss", "mixed"], p=[0.6, 0.2, 0.2])
    w = hi - lo
    if style == "gauss":
        k = max(k, 2)
        means = np.linspace(lo, hi, k) + rng.uniform(-0.1, 0.1, k) * w / k
        sig = rng.uniform(0.6, 1.5) * w / (k - 1)
        return [Membership("gaussmf", (float(m), float(sig))) for m in means]
    mfs = _chain(rng, lo, hi, k)
    if style == "mixed":
        mfs.append(Membership("gaussmf", (rng.uniform(lo, hi), rng.uniform(0.05, 0.5) * w)))
    return mfs


def scaled(curve, factor):
    """``curve`` times ``factor``: the same shape at another force scale."""
    if isinstance(curve, PowerLaw):
        return PowerLaw(curve.coefficient * factor, curve.exponent)
    if isinstance(curve, PolynomialResistance):
        return PolynomialResistance(tuple(c * factor for c in curve.coefficients))
    return TabulatedResistance(curve.speed, curve.force * factor)


def flat_table(rng, lo, hi):
    """A table on exactly [lo, hi] with near-flat stretches: a third to a half of the
    increments of c*u|u| shrunk by 1e-3 to 1e-6."""
    k = int(rng.integers(7, 14))
    speed = np.unique(np.concatenate([[lo], np.sort(rng.uniform(lo, hi, k - 2)), [hi]]))
    base = 10 ** rng.uniform(0, 3) * speed * np.abs(speed)
    steps = np.diff(base)
    flat = rng.random(steps.size) < rng.uniform(1 / 3, 1 / 2)
    steps = np.where(flat, steps * 10 ** rng.uniform(-6, -3, steps.size), steps)
    steps = np.maximum(steps, 1e-8 * np.max(steps))
    force = np.concatenate([[0.0], np.cumsum(steps)])
    force -= np.interp(0.0, speed, force) if lo < 0 else 0.0
    return TabulatedResistance(speed, force)


def narrow_curve(rng, lo, hi, bounded):
    """A CallableResistance ``c u|u|^(e-1)`` plus a smooth step of 5-30 % of R(hi) over a
    width of 1e-3 to 1e-2 of the range (a narrow feature), with its derivative bound when
    ``bounded``."""
    c, e = 10 ** rng.uniform(0, 3), rng.uniform(1.5, 2.5)
    w = hi - lo
    h = rng.uniform(0.05, 0.3) * c * max(abs(lo), hi) ** e
    us = rng.uniform(lo + 0.1 * w, hi - 0.1 * w)
    d = w * 10 ** rng.uniform(-3, -2)
    off = math.tanh(-us / d)

    def function(u):
        u = np.asarray(u, dtype=float)
        return c * u * np.abs(u) ** (e - 1) + 0.5 * h * (np.tanh((u - us) / d) - off)

    top = max(abs(lo), abs(hi))
    bound = (c * e * top ** (e - 1) + 0.5 * h / d) * 1.001 if bounded else None
    return CallableResistance(function, derivative_bound=bound)


def near_linear(rng):
    """R = c u |u|^(e-1) with e in [1, 1.06] (exactly 1 in a third), or a linear
    polynomial with a quadratic term of 1e-4 to 1e-2 of it."""
    c = 10 ** rng.uniform(0, 3)
    if rng.random() < 0.5:
        return PowerLaw(c, 1.0 if rng.random() < 1 / 3 else rng.uniform(1.0, 1.06))
    return PolynomialResistance((c, c * 10 ** rng.uniform(-4, -2), 0.0))


def random_model(rng, unit=False, curve_kind=None):
    """A random model; ``unit`` puts it on a range ending at 1 m/s with R(1 m/s) = 1 N and
    a mass of 1-100 kg, the scale of the fixed njit laws. ``curve_kind`` picks the curve
    of an edge class ("narrow", "narrow-bare", "flat-table", "near-linear"); those get
    only ``trapmf``/``trimf`` regimes, so that their results may claim rigour."""
    hi = 1.0 if unit else 10 ** rng.uniform(-0.5, 1.3)
    lo = -hi * rng.uniform(0.1, 0.6) if rng.random() < 1 / 3 else hi * rng.uniform(0, 0.4)
    if curve_kind in ("narrow", "narrow-bare"):
        curve = narrow_curve(rng, lo, hi, curve_kind == "narrow")
    elif curve_kind == "flat-table":
        curve = flat_table(rng, lo, hi)
    elif curve_kind == "near-linear":
        curve = near_linear(rng)
    else:
        curve = random_curve(rng, lo, hi)
    if unit:
        curve = scaled(curve, 1.0 / float(curve(hi)))
    whole = linearize(curve, lo, hi).speed_band  # 0 for a linear R: one exact rule
    # (coarser for a narrow feature: each rule's certified line search costs ~ L / band)
    low = -0.7 if curve_kind in ("narrow", "narrow-bare") else -1.3
    tol = (whole or 0.01 * (hi - lo)) * 10 ** rng.uniform(low, 0.3)
    if curve_kind is None:
        mfs = random_memberships(rng, lo, hi)
    else:
        mfs = _chain(rng, lo, hi, int(rng.integers(1, 5)))
    regimes = [Regime(f"r{i}", mf) for i, mf in enumerate(mfs)]
    r_hi = float(curve(hi))
    diameter = (r_hi / (1025.0 * 0.5 * 4.0)) ** 0.25  # ~R(hi) of bollard pull at 2 rev/s
    prop = Propeller(diameter, (0.5, -rng.uniform(0.1, 0.6)), wake_fraction=0.2,
                     thrust_deduction=0.15)
    return SurgeModel(mass=10 ** rng.uniform(0, 2 if unit else 6), curve=curve,
                      speed_range=(lo, hi),
                      tolerance=tol, regimes=regimes, propeller=prop)


# -- random thrust programmes ---------------------------------------------------------


def sided(times, values, tt, mid):
    """Rows of the Programme ``(times, values)`` at ``tt`` on the segment in force at
    ``mid``: one-sided at the corners and jumps of the piece that contains ``mid``."""
    k = int(np.searchsorted(times, mid, side="right")) - 1
    if k < 0:
        return values[:, 0]
    if k >= times.size - 1:
        return values[:, -1]
    lam = min(max((tt - times[k]) / (times[k + 1] - times[k]), 0.0), 1.0)
    return values[:, k] + lam * (values[:, k + 1] - values[:, k])


def corner_programme(rng, t, rows, level, flat=False):
    """A :class:`~fuzzyship.programme.Programme` of ``rows`` rows of ``level(rows)``
    values: 1-6 random corners (some before ``t[0]`` or after ``t[-1]``), half of them
    true jumps (a repeated time), and 0-2 pulses of 1e-4 to 3e-2 of the span (two jumps);
    ``flat`` holds the value between corners (every corner a jump)."""
    t0, span = float(t[0]), float(t[-1] - t[0])
    times, cols = [], []
    for x in np.sort(t0 + span * rng.uniform(-0.1, 1.1, int(rng.integers(1, 7)))):
        if flat and cols:  # hold the last value up to the jump
            times.append(x)
            cols.append(cols[-1])
        times.append(x)
        cols.append(level(rows))
        if not flat and rng.random() < 0.5:  # twice: a jump at x
            times.append(x)
            cols.append(level(rows))
    before = Corners(times, np.array(cols).T)
    for _ in range(int(rng.integers(0, 3))):
        start = t0 + span * rng.uniform(0.02, 0.95)
        width = span * 10 ** rng.uniform(-4.0, -1.5)
        height = level(rows)
        for x, pair in ((start, (before(start), height)),
                        (start + width, (height, before(start + width)))):
            for value in pair:
                times.append(x)
                cols.append(np.reshape(value, rows))
    order = np.argsort(times, kind="stable")
    return Corners(np.asarray(times)[order], np.asarray(cols)[order].T)


class Programme:
    """Thrust of ``n`` scenarios: the ``simulate`` arguments and each scenario's ``T(t, u)``."""

    def __init__(self, rng, model, kind, n, t, njit=False, period=None):
        self.kind, self.t, self.model = kind, t, model
        self.njit, self.declared = njit, {}
        #: reference tolerances: the edge classes are checked against rtol 1e-12
        self.ref_rtol = EDGE_RTOL if kind in (*CALLABLE, *CURVED) else REF_RTOL
        self.ref_max_step = math.inf
        self.edges = np.empty((n, 0))  # per-scenario jump times of a callable
        lo, hi = model.speed_range
        curve = model.curve
        w = hi - lo

        def speeds(size):
            return rng.uniform(lo + 0.02 * w, hi - 0.02 * w, size)

        if kind == "constant":
            self.values = curve(speeds(n))
        elif kind == "touch":
            # the tightest case: steady speeds where a blended bound (nearly) touches R,
            # so a bound and the exact speed converge to the same equilibrium
            grid = np.linspace(lo, hi, 4001)
            r = curve(grid)
            r_lo, r_hi = model.resistance_bounds(grid)
            gap = np.minimum(r - r_lo, r_hi - r)
            inner = (grid > lo + 0.01 * w) & (grid < hi - 0.01 * w)
            close = grid[inner][np.argsort(gap[inner])[: max(4, n // 4)]]
            self.values = curve(rng.choice(close, n))
        elif kind == "samples":
            level = curve(speeds((n, 4)))
            corner = np.sort(rng.uniform(t[0], t[-1], (n, 3)), axis=1)
            self.values = np.stack([np.interp(t, np.concatenate([[t[0]], c]), lv)
                                    for c, lv in zip(corner, level, strict=True)])
        elif kind == "time":
            ua, ub = np.sort(speeds((2, n)), axis=0)
            self.base, self.amp = curve(ua), curve(ub) - curve(ua)
            self.omega = rng.uniform(0.5, 6.0, n) * 2 * np.pi / (t[-1] - t[0])
            self.phase = rng.uniform(0, 2 * np.pi, n)
        elif kind == "controller":
            self.u_ref = speeds(n)
            t_lo, t_hi = np.sort(curve(speeds((2, n))), axis=0)
            self.t_min, self.t_max = np.minimum(t_lo, curve(self.u_ref)), np.maximum(
                t_hi, curve(self.u_ref))
            slope = np.maximum(curve.derivative(self.u_ref), (curve(hi) - curve(lo)) / w)
            self.gain = slope * 10 ** rng.uniform(-0.3, 1.3, n)
        elif kind == "rpm":
            prop = model.propeller
            targets = speeds((n, 2))
            rev = prop.shaft_speed_for(targets, curve(targets))  # steady at each target
            corner = np.sort(rng.uniform(t[0], t[-1], n))
            self.values = np.stack(  # shaft speeds [rev/s]
                [np.interp(t, [t[0], c, c + 0.05 * (t[-1] - t[0])], [r[0], r[0], r[1]])
                 for c, r in zip(corner, rev, strict=True)])
        elif kind in CALLABLE:
            self._edge_callable(rng, kind, n, t, speeds, period)
        elif kind in ("programme", *SUMMARY, *CURVED):
            # one row per scenario, or one shared by all
            rows = n if rng.random() < 0.7 else 1
            self.prog = corner_programme(rng, t, rows, lambda r: curve(speeds(r)),
                                         flat=kind == "summary")
        elif kind in UNIT:
            self.law = LAWS[kind]
        elif kind in FEEDBACK:
            # constant limits between R at two speeds of the range: the true speed stays in
            # the range, and the saturation may bind; or the propeller's own, at -n_max
            # and +n_max, which move with the speed (compiled, an estimated margin)
            if kind == "feedback":
                self.limits = tuple(float(x) for x in np.sort(curve(speeds(2))))
            else:
                # full ahead and astern near the ~R(hi) bollard pull of 2 rev/s
                top = float(rng.uniform(1.5, 2.5))
                self.limits = PropellerLimits(dataclasses.replace(model.propeller,
                                                                  max_shaft_speed=top))
            # a constant reference shared by all, or one Programme row per scenario
            self.ref = float(speeds(1)[0]) if rng.random() < 0.4 else corner_programme(
                rng, t, n, speeds)
            at = np.ravel(self.ref.values if isinstance(self.ref, Corners) else self.ref)
            slope = max(float(np.max(curve.derivative(at))), (curve(hi) - curve(lo)) / w)
            self.gain = float(slope * 10 ** rng.uniform(-0.3, 1.3))
            self.law = SpeedFeedback(model, self.ref, self.gain, thrust_limits=self.limits)
        else:  # pragma: no cover
            raise ValueError(kind)

    def _edge_callable(self, rng, kind, n, t, speeds, period):
        """Callables that change between outputs: jumps, a short pulse, or a fast periodic
        thrust; a fixed njit law on a unit model (``self.njit``) or a vectorised Python
        function with per-scenario times and levels. The declarations that make them
        safe go to ``self.declared`` unless the class is "-bare"."""
        base = kind.removesuffix("-bare")
        curve = self.model.curve
        t0, span = float(t[0]), float(t[-1] - t[0])
        if self.njit:
            self.law = EDGE_LAWS[base]
            if base == "jump":
                self.edges = np.tile(NJIT_JUMPS, (n, 1))
            elif base == "pulse":
                self.edges = np.tile(NJIT_PULSE, (n, 1))
            else:
                self.period = NJIT_PERIOD
        elif base == "jump":
            k = int(rng.integers(1, 5))
            self.edges = np.sort(t0 + span * rng.uniform(0.02, 0.98, (n, k)), axis=1)
            self.levels = curve(speeds((n, k + 1)))
        elif base == "pulse":
            start = t0 + span * rng.uniform(0.05, 0.9, n)
            width = span * 10 ** rng.uniform(-4.0, -1.5, n)
            self.edges = np.stack([start, start + width], axis=1)
            self.levels = np.stack([curve(speeds(n)), curve(speeds(n)), np.zeros(n)], axis=1)
            self.levels[:, 2] = self.levels[:, 0]
        else:
            ua, ub = np.sort(speeds((2, n)), axis=0)
            self.base, self.amp = curve(ua), curve(ub) - curve(ua)
            # whole periods between outputs (run_batch draws t so): every output sees the
            # same phase
            self.period = float(t[1] - t[0]) / max(1, round(float(t[1] - t[0]) / period))
            self.phase = rng.uniform(0, 2 * np.pi, n)
            self.law = None
        if base in ("jump", "pulse") and not self.njit:
            self.law = None
        if base == "fast":
            self.ref_max_step = self.period / 4
        if kind in BARE:
            return
        if base == "fast":
            self.declared = {"breakpoints": [], "max_step": self.period / 16}
        else:
            self.declared = {"breakpoints": self.edges}

    def _python_edge(self, tt, u, mid):
        """The Python edge callable at ``tt`` (one-sided on the piece holding ``mid``)."""
        if self.kind.startswith("fast"):
            return self.base + self.amp * (0.5 + 0.5 * np.cos(
                2 * np.pi * tt / self.period + self.phase)) + 0.0 * u
        # ``tt`` and ``mid`` are one time or one per scenario (the engine's lock-step lines)
        k = np.sum(self.edges <= np.reshape(mid, (-1, 1)), axis=1)
        return self.levels[np.arange(self.levels.shape[0]), k] + 0.0 * u

    def kwargs(self):
        if self.kind in CALLABLE:
            if self.njit:
                return {"thrust": self.law, **self.declared}
            return {"thrust": lambda tt, u: self._python_edge(tt, u, tt), **self.declared}
        if self.kind in ("programme", *SUMMARY, *CURVED):
            return {"thrust": self.prog}
        if self.kind in (*UNIT, *FEEDBACK):
            return {"thrust": self.law}
        if self.kind in ("constant", "touch", "samples"):
            return {"thrust": self.values}
        if self.kind == "rpm":
            return {"shaft_speed": self.values}
        if self.kind == "time":
            return {"thrust": lambda tt, u: self.base + self.amp * (
                0.5 + 0.5 * np.sin(self.omega * tt + self.phase))}
        return {"thrust": lambda tt, u: np.clip(
            self.model.curve(self.u_ref) + self.gain * (self.u_ref - u), self.t_min, self.t_max)}

    def corners(self):
        """Interior times where the programme changes slope or jumps."""
        if self.kind in CALLABLE:
            times = np.unique(self.edges)
            return times[(times > self.t[0]) & (times < self.t[-1])]
        if self.kind in ("programme", *SUMMARY, *CURVED) or (
                self.kind in FEEDBACK and isinstance(self.ref, Corners)):
            times = np.unique((self.prog if self.kind not in FEEDBACK else self.ref).times)
            return times[(times > self.t[0]) & (times < self.t[-1])]
        if self.kind not in ("samples", "rpm"):
            return np.empty(0)
        slope = np.diff(self.values, axis=-1) / np.diff(self.t)
        jump = np.abs(np.diff(slope, axis=-1)) > 1e-12 * (np.max(np.abs(slope)) + 1e-300)
        return self.t[1:-1][np.any(jump, axis=0)]

    def thrust(self, tt, u, mid=None):
        """Thrust [N] of every scenario at time ``tt`` and speeds ``u`` (shape (n,)); a
        Programme on the segment in force at ``mid`` (default ``tt``)."""
        mid = tt if mid is None else mid
        if self.kind in CALLABLE:
            if not self.njit:
                return self._python_edge(tt, u, mid)
            # the fixed law, one-sided: evaluated inside the piece that holds ``mid``
            edges = np.unique(self.edges)
            k = int(np.searchsorted(edges, mid, side="right"))
            lo = edges[k - 1] if k > 0 else -np.inf
            hi = edges[k] if k < edges.size else np.inf
            inner = min(max(float(tt), lo), float(np.nextafter(hi, -np.inf)))
            return np.array([self.law(inner, float(x)) for x in u])
        if self.kind in ("programme", *SUMMARY, *CURVED):
            values = np.asarray(self.prog.values, dtype=float).reshape(-1, self.prog.times.size)
            return np.broadcast_to(sided(self.prog.times, values, tt, mid), u.shape)
        if self.kind in UNIT:
            return np.array([self.law(float(tt), float(x)) for x in u])
        if self.kind in FEEDBACK:
            r = self.ref
            if isinstance(r, Corners):
                r = sided(r.times, np.asarray(r.values, dtype=float), tt, mid)
            demand = self.model.thrust_for_speed(r) + self.gain * (r - u)
            low, high = self.limits(u) if callable(self.limits) else self.limits
            return np.clip(demand, low, high)
        if self.kind in ("constant", "touch"):
            return self.values
        if self.kind == "samples":
            return np.array([np.interp(tt, self.t, v) for v in self.values])
        if self.kind == "rpm":
            n = np.array([np.interp(tt, self.t, v) for v in self.values])
            return self.model.propeller.net_thrust(u, n)
        return self.kwargs()["thrust"](tt, u)


def reference(model, programme, t, u0):
    """Exact speeds of all scenarios, one decoupled system (see the module notes).

    Programmes sampled on ``t`` have corners at some sample times, and Programmes have
    their corners and jumps; the integration is restarted there, since stepping through a
    corner costs accuracy, and each piece sees the programme one-sided.
    """
    curve, m = model.curve, model.total_mass
    dlo, dhi = curve.domain
    n = len(u0)
    scale = max(1.0, *(abs(x) for x in model.speed_range))

    def rhs(tt, y, mid):
        # stages may poke past a table's end when u0 sits on it; the true speed never does
        return (programme.thrust(tt, y, mid) - curve(np.clip(y, dlo, dhi))) / m

    edges = np.concatenate([[t[0]], programme.corners(), [t[-1]]])
    out, y0 = np.empty((n, len(t))), np.asarray(u0, dtype=float)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        sel = (t >= a) & (t <= b)
        sol = solve_ivp(rhs, (a, b), y0, method="DOP853", t_eval=t[sel], dense_output=True,
                        rtol=programme.ref_rtol / math.sqrt(n),
                        atol=1e-13 * scale * programme.ref_rtol / REF_RTOL,
                        max_step=programme.ref_max_step, args=(0.5 * (a + b),))
        if sol.status != 0:
            raise RuntimeError(sol.message)
        out[:, sel] = sol.y
        y0 = sol.sol(b)
    return out


# -- interval parameters: a family of ships ----------------------------------------------


def random_uncertainty(rng, model):
    """Random sub-intervals: k in (0.5, 1.5), the mass within 20 % of the model's, a force
    within 20 % of R(hi), a current within 20 % of the range (astern ranges; else c <= 0),
    w and t_d in [0, 0.4]; each given with probability 1/2 to 2/3, at least one."""
    lo, hi = model.speed_range

    def sub(a, b):
        return tuple(float(x) for x in np.sort(rng.uniform(a, b, 2)))

    kw = {}
    if rng.random() < 0.6:
        kw["resistance_factor"] = sub(0.5, 1.5)
    if rng.random() < 0.6:
        kw["mass"] = sub(0.8 * model.total_mass, 1.2 * model.total_mass)
    if rng.random() < 0.6:
        r = 0.2 * float(model.curve(hi))
        kw["disturbance_force"] = sub(-r, r)
    if rng.random() < 2 / 3:
        c = 0.2 * (hi - lo)
        kw["current"] = sub(-c, c if lo < 0 else 0.0)
    if rng.random() < 0.5:
        kw["wake_fraction"] = sub(0.0, 0.4)
    if rng.random() < 0.5:
        kw["thrust_deduction"] = sub(0.0, 0.4)
    if not kw:
        kw["resistance_factor"] = sub(0.5, 1.5)
    try:
        Uncertainty(**kw).check(model)
    except ParameterError as exc:  # a current on a curve that does not increase
        if "increases with speed" not in str(exc):
            raise
        kw.pop("current")
        kw = kw or {"resistance_factor": sub(0.5, 1.5)}
    return Uncertainty(**kw)


def _iv(unc, name, default):
    iv = getattr(unc, name)
    return (default, default) if iv is None else (float(iv[0]), float(iv[1]))


class Member:
    """One member per scenario: constant ``k, m, w, t_d`` (arrays of shape (n,)) and
    histories ``d(t, mid)``, ``c(t, mid)`` inside their bounds; ``edges`` are the switch
    times of a switching history (one-sided on the piece that holds ``mid``)."""

    def __init__(self, rng, unc, model, how, n, t):
        prop = model.propeller
        ivs = [_iv(unc, "resistance_factor", 1.0), _iv(unc, "mass", model.total_mass),
               _iv(unc, "wake_fraction", prop.wake_fraction),
               _iv(unc, "thrust_deduction", prop.thrust_deduction)]
        d_iv, c_iv = _iv(unc, "disturbance_force", 0.0), _iv(unc, "current", 0.0)
        self.edges = np.empty(0)
        # the low corner has the most resistance and the least force, the high the reverse
        if how in ("low corner", "high corner"):
            pick = 1 if how == "low corner" else 0
            self.k, self.m, self.w, self.td = (np.full(n, iv[pick]) for iv in ivs)
            d, c = d_iv[1 - pick], c_iv[1 - pick]
            self.d = lambda tt, mid: d
            self.c = lambda tt, mid: c
            return
        if how == "random corner":
            self.k, self.m, self.w, self.td = (np.where(rng.random(n) < 0.5, *iv) for iv in ivs)
            d = np.where(rng.random(n) < 0.5, *d_iv)
            c = np.where(rng.random(n) < 0.5, *c_iv)
        else:
            self.k, self.m, self.w, self.td = (rng.uniform(*iv, n) for iv in ivs)
            d, c = rng.uniform(*d_iv, n), rng.uniform(*c_iv, n)
        if how in ("random corner", "interior"):
            self.d = lambda tt, mid: d
            self.c = lambda tt, mid: c
            return
        span = float(t[-1] - t[0])
        if how == "smooth":
            self.d, self.c = (self._smooth(rng, *iv, n, span) for iv in (d_iv, c_iv))
            return
        self.edges = np.sort(t[0] + span * rng.uniform(0.01, 0.99, int(rng.integers(1, 6))))
        self.d, self.c = (self._switch(rng, *iv, n, self.edges) for iv in (d_iv, c_iv))

    @staticmethod
    def _smooth(rng, lo, hi, n, span):
        f1, f2 = (2 * np.pi * rng.uniform(0.2, 4.0, n) / span for _ in range(2))
        ph = rng.uniform(0, 2 * np.pi, n)
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        return lambda tt, m_: mid + half * np.sin(f1 * tt + ph) * np.cos(f2 * tt)

    @staticmethod
    def _switch(rng, lo, hi, n, edges):
        # each piece at the low end, the high end or inside, per scenario
        pick = rng.integers(0, 3, (edges.size + 1, n))
        values = np.where(pick == 0, lo, np.where(pick == 1, hi, rng.uniform(lo, hi, pick.shape)))
        return lambda tt, mid: values[int(np.searchsorted(edges, mid, side="right"))]


def members_reference(model, programme, t, u0, members):
    """Exact speeds ``(len(members), n, len(t))`` of every member of every scenario, one
    decoupled system as :func:`reference`, restarted at corners and switch times too."""
    curve = model.curve
    dlo, dhi = curve.domain
    n, count = len(u0), len(members)
    scale = max(1.0, *(abs(x) for x in model.speed_range))
    prop = model.propeller
    rpm = programme.kind == "rpm"

    wet = dataclasses.replace(prop, wake_fraction=0.0, thrust_deduction=0.0)
    k, m, w, td = (np.stack([getattr(mb, a) for mb in members]) for a in ("k", "m", "w", "td"))

    def rhs(tt, y, mid):
        u = y.reshape(count, n)
        c = np.stack([np.broadcast_to(mb.c(tt, mid), (n,)) for mb in members])
        d = np.stack([np.broadcast_to(mb.d(tt, mid), (n,)) for mb in members])
        if rpm:
            shaft = np.array([np.interp(tt, programme.t, v) for v in programme.values])
            # (1 - t_d) T_open((1 - w)(u - c)/D, n): the wake enters as a scaled speed
            force = (1 - td) * wet.thrust((1 - w) * (u - c), shaft)
        else:
            force = programme.thrust(tt, u, mid)
        v = np.clip(u - c, dlo, dhi)
        return ((force - k * curve(v) + d) / m).ravel()

    edges = np.unique(np.concatenate([[t[0], t[-1]], programme.corners(),
                                      *(mb.edges for mb in members)]))
    edges = edges[(edges >= t[0]) & (edges <= t[-1])]
    out = np.empty((count * n, len(t)))
    y0 = np.tile(np.asarray(u0, dtype=float), count)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        sel = (t >= a) & (t <= b)
        sol = solve_ivp(rhs, (a, b), y0, method="DOP853", t_eval=t[sel], dense_output=True,
                        rtol=REF_RTOL / math.sqrt(count * n), atol=1e-13 * scale,
                        args=(0.5 * (a + b),))
        if sol.status != 0:
            raise RuntimeError(sol.message)
        out[:, sel] = sol.y
        y0 = sol.sol(b)
    return out.reshape(count, n, len(t))


# -- the run -----------------------------------------------------------------------------


def run_batch(seed, n, kinds=PROGRAMMES):
    """One random model with ``n`` scenarios; returns the counts of this batch."""
    rng = np.random.default_rng(seed)
    kind = kinds[int(rng.integers(len(kinds)))]
    inner = kind
    if kind in UNCERTAIN:
        inner = UNCERTAIN[kind][int(rng.integers(len(UNCERTAIN[kind])))]
    refused = -1
    model = None
    njit = kind in CALLABLE and rng.random() < 0.5  # a fixed njit law on a unit model
    while model is None:
        refused += 1
        try:
            model = random_model(rng, unit=kind in UNIT or njit,
                                 curve_kind=kind if kind in CURVED else None)
        except ParameterError as exc:
            # automatic rule nodes refused for a table whose band does not grow with
            # the interval (partition.rule_nodes assumes it does); nothing else may fail
            # (or a tolerance they cannot meet, for a narrow feature or a near-flat stretch)
            if not any(m in str(exc) for m in ("not increasing", "above tolerance",
                                               "could not place rule nodes")):
                raise
            model = None
    lo, hi = model.speed_range
    period = None
    slopes = [r.slope for r in model.rules]
    # (a near-flat table's median slope would make its horizon huge: its fastest rule sets it)
    tau = model.total_mass / float(np.max(slopes) if kind == "flat-table" else np.median(slopes))
    end = tau * rng.uniform(1.0, 6.0)
    if kind in SUMMARY:
        t = np.array([0.0, end])  # the extremes come from the integration's steps
    elif kind in ("programme", *CURVED):
        t = np.linspace(0.0, end, int(rng.integers(2, 13)))  # pulses between outputs
    elif njit and kind.startswith("fast"):
        # output spacings of whole periods of the law (5, 2.5, 1.25, 1 s)
        t = np.linspace(0.0, NJIT_END, int(rng.choice([3, 5, 9, 11])))
    elif njit:
        t = np.linspace(0.0, NJIT_END, int(rng.integers(2, 7)))
    elif kind.startswith("fast"):
        # a period of 1e-2 to 0.3 time constants, 3-15 whole periods between outputs
        period = tau * 10 ** rng.uniform(-2.0, -0.5)
        k = int(rng.integers(3, 7))
        t = np.linspace(0.0, (k - 1) * int(rng.integers(3, 16)) * period, k)
    elif kind in CALLABLE:
        t = np.linspace(0.0, end, int(rng.integers(2, 7)))  # changes between outputs
    else:
        t = np.linspace(0.0, end, int(rng.integers(30, 120)))
    prog = Programme(rng, model, inner, n, t, njit=njit,
                     period=period if kind.startswith("fast") and not njit else None)
    u0 = rng.uniform(lo, hi, n)
    u0[rng.random(n) < 0.1] = lo
    u0[rng.random(n) < 0.1] = hi
    extra = {}
    if kind in UNCERTAIN:
        extra["uncertainty"] = random_uncertainty(rng, model)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DomainWarning)
        if kind in SUMMARY:
            runs = [model.simulate(t=t, u0=u0, outputs=o, **prog.kwargs())
                    for o in ("summary", "final")]
        else:
            try:
                runs = [model.simulate(t=t, u0=u0, **prog.kwargs(), **extra)]
            except ParameterError as exc:
                if kind not in (*CALLABLE, *CURVED):
                    raise
                # an edge class the engine refuses (e.g. its step limit): reported
                return _refused_run(seed, kind, n, refused, model, exc)
    res = runs[0]
    exits = [e for r in runs for e in r.exits]
    exited = {e.scenario for e in exits if e.trajectory in ("lower", "upper")}
    ratios = []
    ordered, nominal_excess = True, 0.0  # no current interval: the nominal must be inside
    if kind in SUMMARY:
        checked, bad, margin, inside, excess = summary_checks(model, prog, t, u0, runs, exited)
    elif kind in UNCERTAIN:
        unc = extra["uncertainty"]
        members = [Member(rng, unc, model, how, n, t) for how in MEMBERS]
        exact = members_reference(model, prog, t, u0, members)
        valid = res.valid
        slack = SLACK * np.maximum(1.0, np.abs(exact))
        bad = int(np.sum(valid & ((res.lower - exact > slack) | (exact - res.upper > slack))))
        excess = _excess(res.lower - exact, exact - res.upper, np.broadcast_to(valid, exact.shape))
        rel = np.minimum(exact - res.lower, res.upper - exact) / np.maximum(1.0, np.abs(exact))
        later = np.broadcast_to(valid[:, 1:], rel[..., 1:].shape)
        margin = float(np.min(rel[..., 1:][later])) if later.any() else math.inf
        checked = int(valid.sum()) * len(members)
        inside = bool(np.all((res.nominal >= res.lower) & (res.nominal <= res.upper) | ~valid))
        # the nominal is sure to lie between the bounds only without a spread current
        ordered = unc.encloses_nominal
        nominal_excess = _excess(res.lower - res.nominal, res.nominal - res.upper, valid)
        # tightness: the band at the end against the spread of the members' final speeds
        # (scenarios whose members agree to within 100 slacks, e.g. a wake interval under
        # a plain thrust, are left out: their spread is the reference's own error)
        spread = np.ptp(exact[..., -1], axis=0)
        ends = valid[:, -1] & (spread > 100 * SLACK * np.maximum(1.0, np.abs(exact[0, :, -1])))
        ratios = ((res.upper[:, -1] - res.lower[:, -1])[ends] / spread[ends]).tolist()
        ratios += [math.nan] * int(np.sum(valid[:, -1] & ~ends))
    else:
        exact = reference(model, prog, t, u0)
        valid = res.valid
        slack = SLACK * np.maximum(1.0, np.abs(exact))
        bad = int(np.sum(valid & ((res.lower - exact > slack) | (exact - res.upper > slack))))
        excess = _excess(res.lower - exact, exact - res.upper, valid)
        # worst margin after t0 (at t0 all three speeds are u0 and the margin is 0)
        rel = np.minimum(exact - res.lower, res.upper - exact) / np.maximum(1.0, np.abs(exact))
        later = valid[:, 1:]
        margin = float(np.min(rel[:, 1:][later])) if later.any() else math.inf
        checked = int(valid.sum())
        inside = bool(np.all((res.nominal >= res.lower) & (res.nominal <= res.upper) | ~valid))
    warned = any(issubclass(w.category, DomainWarning) for w in caught)
    return {
        "seed": seed,
        "refused": refused,
        "kind": kind,
        "cases": n,
        "checked": checked,
        "violations": bad,
        "exits": len(exited),
        "warned": warned == bool(exits),
        "other_warnings": sorted({f"{w.category.__name__}: {str(w.message)[:100]}"
                                  for w in caught if not issubclass(w.category, DomainWarning)}),
        "worst": margin,
        "model": repr(model),
        "nominal_inside": inside,
        # False under a current interval of positive width, where nothing orders the
        # nominal line against the bounds (a nominal outside is then reported, not failed)
        "nominal_ordered": bool(ordered),
        "nominal_excess": nominal_excess,
        "ratios": ratios,
        "excess": excess,
        # results (simulate calls) of this batch that claim rigour, and of those how many
        # violate: the failure metric of the "-bare" classes
        "results": len(runs),
        "rigorous": sum(bool(r.rigorous) for r in runs),
        "false_claims": int(bad > 0) * sum(bool(r.rigorous) for r in runs),
        # a curve without its derivative bound must not be certified
        "uncertified_ok": kind != "narrow-bare" or not model.certified,
    }


def _refused_run(seed, kind, n, refused, model, exc):
    """The counts of a batch whose ``simulate`` call raised: nothing checked, the error
    reported (and counted as a failure in ``main``)."""
    return {"seed": seed, "refused": refused, "kind": kind, "cases": n, "checked": 0,
            "violations": 0, "exits": 0, "warned": True,
            "other_warnings": [f"simulate raised ParameterError: {str(exc)[:100]}"],
            "worst": math.inf, "model": repr(model), "nominal_inside": True,
            "nominal_ordered": True, "nominal_excess": 0.0, "ratios": [],
            "excess": 0.0, "results": 0, "rigorous": 0, "false_claims": 0,
            "uncertified_ok": True, "error": str(exc)}


def nominal_fails(r):
    """True when batch ``r``'s nominal left the bounds where they are sure to hold it:
    outside the undeclared classes, and without a spread current interval."""
    return r["kind"] not in BARE and r["nominal_ordered"] and not r["nominal_inside"]


def fails(r):
    """True when batch ``r`` fails: a member or exact speed outside the bounds (outside
    the undeclared classes), a nominal outside bounds that are sure to hold it, a false
    claim of rigour, a certified narrow-bare model, or a refused ``simulate`` call."""
    return bool((r["kind"] not in BARE and r["violations"]) or nominal_fails(r)
                or r["false_claims"] or not r["uncertified_ok"]
                or ("error" in r and r["kind"] not in BARE))


def _excess(below, above, valid):
    """The largest amount [m/s] by which the exact speed lies outside the bounds at a
    checked point (0 when it never does)."""
    worst = np.where(valid, np.maximum(below, above), -np.inf)
    return max(0.0, float(np.max(worst))) if worst.size else 0.0


def summary_checks(model, prog, t, u0, runs, exited):
    """Checks of an ``outputs="summary"`` and an ``outputs="final"`` run: the summary's
    minimum (lower) and maximum (upper) against the exact extremes over 400 times plus
    every corner (which lie within the exact extremes), and both final values, for each
    scenario whose bounds stayed in the range. Returns (checked, violations, worst
    margin over the final values, nominal inside)."""
    summary, final = runs
    fine = np.unique(np.concatenate([np.linspace(t[0], t[-1], 400), prog.corners()]))
    exact = reference(model, prog, fine, u0)
    ok = ~np.isin(np.arange(len(u0)), list(exited))
    scale = np.maximum(1.0, np.abs(exact))
    low, high = np.argmin(exact, axis=1), np.argmax(exact, axis=1)
    rows = np.arange(len(u0))
    e_min, e_max, e_end = exact[rows, low], exact[rows, high], exact[:, -1]
    finals = [(e_end - r.final.lower, r.final.upper - e_end) for r in (summary, final)]
    # four checked values per scenario: the minimum, the maximum and the two final values
    bad = [e_min - summary.minimum.lower < -SLACK * scale[rows, low],
           summary.maximum.upper - e_max < -SLACK * scale[rows, high]]
    bad += [np.minimum(*f) < -SLACK * scale[:, -1] for f in finals]
    # the extremes often sit at t0, where the margin is 0: the worst margin is the finals'
    rel = np.min([np.minimum(*f) for f in finals], axis=0) / scale[:, -1]
    inside = all(np.all(((r.final.lower <= r.final.nominal) & (r.final.nominal <= r.final.upper))
                        | ~ok) for r in runs)
    inside &= bool(np.all(((summary.minimum.lower <= summary.minimum.nominal)
                           & (summary.maximum.nominal <= summary.maximum.upper)) | ~ok))
    violations = int(sum(int(np.sum(b & ok)) for b in bad))
    gaps = [summary.minimum.lower - e_min, e_max - summary.maximum.upper]
    gaps += [-np.minimum(*f) for f in finals]
    excess = max(_excess(g, g, ok) for g in gaps)
    return (4 * int(ok.sum()), violations, float(np.min(rel[ok])) if ok.any() else math.inf,
            inside, excess)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=10_000, help="number of scenarios")
    parser.add_argument("--batch", type=int, default=20, help="scenarios per random model")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--seed", type=int, default=20130275)
    parser.add_argument("--only", default=",".join(ALL_CLASSES),
                        help="comma-separated input classes to draw from")
    args = parser.parse_args(argv)
    kinds = tuple(args.only.split(","))
    if not set(kinds) <= set(ALL_CLASSES):
        parser.error(f"--only: unknown classes {sorted(set(kinds) - set(ALL_CLASSES))}")
    sizes = [args.batch] * (args.cases // args.batch)
    if args.cases % args.batch:
        sizes.append(args.cases % args.batch)
    seeds = np.random.SeedSequence(args.seed).generate_state(len(sizes)).tolist()
    start = time.perf_counter()
    if args.workers > 1:
        with multiprocessing.Pool(args.workers) as pool:
            results = pool.starmap(run_batch, [(s, n, kinds) for s, n in
                                               zip(seeds, sizes, strict=True)], chunksize=1)
    else:
        results = [run_batch(s, n, kinds) for s, n in zip(seeds, sizes, strict=True)]
    elapsed = time.perf_counter() - start
    keys = ("cases", "checked", "violations", "exits", "refused", "results", "rigorous",
            "false_claims")
    total = {k: sum(r[k] for r in results) for k in keys}
    worst = min(results, key=lambda r: r["worst"])
    mismatch = sum(not r["warned"] for r in results)
    # the nominal may leave bounds that missed an undeclared change, or bounds under a spread
    # current (the lines are then not ordered): reported, not a failure
    outside = sum(nominal_fails(r) for r in results)
    outside_bare = sum(not r["nominal_inside"] for r in results if r["kind"] in BARE)
    unordered = [r for r in results if r["kind"] not in BARE and not r["nominal_ordered"]]
    outside_unordered = [r for r in unordered if not r["nominal_inside"]]
    print(f"cases            {total['cases']} ({len(results)} random models)")
    print(f"{'class':<19}{'models':>7}{'cases':>7}{'checked':>10}{'violations':>11}"
          f"{'exits':>7}{'max excess':>12}{'rigorous':>10}  worst margin")
    for kind in kinds:
        mine = [r for r in results if r["kind"] == kind]
        row = {k: sum(r[k] for r in mine) for k in keys}
        least = min((r["worst"] for r in mine), default=math.inf)
        most = max((r["excess"] for r in mine), default=0.0)
        claims = f"{row['rigorous']}/{row['results']}"
        print(f"{kind:<19}{len(mine):>7}{row['cases']:>7}{row['checked']:>10}"
              f"{row['violations']:>11}{row['exits']:>7}{most:>12.2e}{claims:>10}  {least:.3e}")
    claims = f"{total['rigorous']}/{total['results']}"
    most = max((r["excess"] for r in results), default=0.0)
    print(f"{'total':<19}{len(results):>7}{total['cases']:>7}{total['checked']:>10}"
          f"{total['violations']:>11}{total['exits']:>7}{most:>12.2e}{claims:>10}  "
          f"{worst['worst']:.3e}")
    print("                 max excess: the largest amount [m/s] by which the exact speed lay "
          "outside the bounds; rigorous: results claiming rigour / results")
    bare = sum(r["violations"] for r in results if r["kind"] in BARE)
    certified = sum(not r["uncertified_ok"] for r in results)
    print(f"false claims     {total['false_claims']} results claiming rigour while violating "
          "(the failure metric of the classes without declarations)")
    print(f"undeclared       {bare} violations in {', '.join(BARE)} (reported, not failures); "
          f"narrow-bare models certified: {certified}")
    print(f"models refused   {total['refused']} at construction (automatic rule nodes of a "
          "hump table: unsorted or over tolerance), redrawn")
    print(f"checked points   {total['checked']}")
    print(f"violations       {total['violations']} (slack {SLACK:g}*max(1,|u|))")
    print(f"domain exits     {total['exits']} scenarios with a bound leaving the range")
    print(f"worst margin     {worst['worst']:.3e} (min of exact-lower, upper-exact over t > t0,"
          " per max(1,|u|))")
    print(f"                 in batch seed {worst['seed']}: {worst['model']}")
    print(f"warning mismatch {mismatch}; batches with nominal outside the bounds {outside} "
          f"(and {outside_bare} in the undeclared classes, reported)")
    most = max((r["nominal_excess"] for r in outside_unordered), default=0.0)
    print(f"spread current   {len(outside_unordered)} of {len(unordered)} batches with a "
          f"current interval had the nominal outside the bounds, up to {most:.2e} m/s "
          "(not a member, reported: Uncertainty.encloses_nominal)"
          + "".join(f"\n                 seed {r['seed']} ({r['kind']}): "
                    f"{r['nominal_excess']:.2e} m/s" for r in outside_unordered[:10]))
    others = sorted({w for r in results for w in r["other_warnings"]})
    print(f"other warnings   {len(others)} distinct" + "".join(f"\n                 {w}"
                                                            for w in others[:10]))
    errors = [r for r in results if "error" in r and r["kind"] not in BARE]
    print(f"simulate errors  {len(errors)} edge-class batches refused by simulate"
          + "".join(f"\n                 seed {r['seed']} ({r['kind']}): {r['error'][:160]}"
                    for r in errors[:10]))
    # an undeclared class's run that simulate refuses (its bounds crossed) said it
    # could not bound: the honest outcome, reported
    refused = [r for r in results if "error" in r and r["kind"] in BARE]
    print(f"bare refused     {len(refused)} undeclared-class batches refused by simulate "
          "(reported, not failures: the run said it bounds nothing)"
          + "".join(f"\n                 seed {r['seed']} ({r['kind']}): {r['error'][:160]}"
                    for r in refused[:10]))
    failing = [r for r in results if fails(r)]
    print(f"failing models   {len(failing)} (violations, or nominal outside bounds that must "
          "hold it; rerun one with run_batch(seed, n))" + "".join(
              f"\n                 seed {r['seed']} ({r['kind']}, n={r['cases']}): "
              f"{r['violations']} of {r['checked']}, worst margin {r['worst']:.3e}"
              + (", nominal outside" if nominal_fails(r) else "") for r in failing[:20]))
    for kind in (k for k in kinds if k in UNCERTAIN):
        every = np.array([x for r in results if r["kind"] == kind for x in r["ratios"]])
        ratios = every[~np.isnan(every)]
        if ratios.size:
            print(f"tightness        {kind}: band / members' spread at the final time, median "
                  f"{np.median(ratios):.3g}, max {np.max(ratios):.3g} over {ratios.size} "
                  f"scenarios ({len(MEMBERS)} members each; {every.size - ratios.size} with "
                  f"a spread below {100 * SLACK:g}*max(1,|u|) left out)")
    print(f"elapsed          {elapsed:.1f} s on {args.workers} worker(s)")
    strict = total["violations"] - bare  # every class but the undeclared ones: 0 expected
    return 1 if (strict or total["false_claims"] or certified or mismatch or outside
                 or errors) else 0


if __name__ == "__main__":
    raise SystemExit(main())
