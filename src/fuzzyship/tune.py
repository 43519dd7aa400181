"""Tune membership parameters (and optionally rule nodes) with ``scipy.optimize``.

Objectives (``objective=``):

``"resistance"``
    Worst-case nominal resistance error ``max_u |R_nom(u) - R(u)|`` [N] over the
    speed range (a dense grid).
``"speed"``
    Worst-case speed error ``max_t |u_nom(t) - u_exact(t)|`` [m/s] over a set of
    manoeuvres (by default :func:`~fuzzyship.manoeuvres.standard_manoeuvres`:
    acceleration from rest, steps between the regimes and a zero-thrust stop).

Every candidate is built through :class:`~fuzzyship.model.SurgeModel` itself, so a
tuned model passes the same checks as a hand-written one: valid memberships, weights
that sum to one, rule intervals that cover the supports of their weights, and bands
within the tolerance (hence bounds that enclose the curve). Candidates that fail
those checks are simply infeasible. The optimizer is Powell's conjugate-direction
method (derivative-free, since both objectives are maxima) in the box of the bounds,
with line searches that only ever accept an improvement, so the current point stays
feasible and the tuned objective is never worse than the starting one.

What may move
-------------
By default (no ``free=``) only the membership corners that lie where two neighbouring
regimes overlap move, and only within that overlap (:func:`default_free`): a speed
where one regime alone fires keeps that regime, so "manoeuvring" cannot drift up to the
sea speed. The result is rounded to the fewest significant digits that keep the
objective within :data:`ROUND_RTOL` of the optimum, and the report says, with
``report.helpful`` and ``report.verdict``, when the gain is too small to matter.

Speed of the ``"speed"`` objective
----------------------------------
The optimizer evaluates it hundreds of times, so everything that does not depend on
the memberships is done once: the exact non-linear responses
(:func:`fuzzyship.simulate.reference_speed`), the time grid and the manoeuvre's
drive. Each evaluation is one run of the nominal line by the compiled simulation
engine (:func:`fuzzyship.simulate.run_lines`), the same integrator as
:func:`fuzzyship.simulate`. Candidate rule nodes come from memoised reaches of
:func:`~fuzzyship.partition.reach`, so moving a support end costs almost nothing.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from .api import callable_module
from .errors import DomainError, FuzzyshipError, ParameterError, ReferenceFailure
from .membership import PARAM_ROLES, SHAPES, params_in_unit
from .model import Regime, SurgeModel
from .partition import reach, repair_nodes, rule_nodes, staggered_draft
from .programme import Drive, as_drive
from .progress import progress_bar
from .simulate import reference_speed, run_lines

__all__ = [
    "tune",
    "TuneReport",
    "FreeParameters",
    "objective_function",
    "default_bounds",
    "default_free",
    "regime_overlaps",
    "MIN_GAIN",
    "ROUND_RTOL",
    "OBJECTIVES",
]

OBJECTIVES = ("resistance", "speed")
_INFEASIBLE = 1e30
# where the resistance objective samples each cell between two rule nodes [-]
_CELL_SAMPLES = np.linspace(0.0, 1.0, 17)[1:-1]

#: Smallest relative gain ``1 - after/before`` [-] for which a tuning run counts as
#: helpful; below it :attr:`TuneReport.helpful` is False and ``fuzzyship tune`` writes
#: nothing unless ``--force``.
MIN_GAIN = 0.01

#: Tuned numbers are rounded to the fewest significant digits whose model keeps the
#: objective within this relative tolerance [-] of the unrounded optimum.
ROUND_RTOL = 1e-3

# where a smooth membership tail counts as "still firing" when finding overlaps [-]
_TAIL = 1e-3

#: The narrowest ramp [-, a share of the speed range] a tuned trimf, trapmf, smf, zmf or
#: pimf may have inside the range, unless the model had a narrower one: a ramp tuned to
#: zero width is a jump of the blended lines, where a constant thrust between the two
#: sides slides along the jump (the engine stops there, as for a bang-bang law).
MIN_RAMP = 0.02


def _interior_ramps(membership, lo: float, hi: float) -> list[float]:
    """Widths [m/s] of a membership's ramps, between two position parameters, that reach
    into (lo, hi): those of trimf, trapmf, smf, zmf and pimf."""
    p = membership.params
    edges = {"trapmf": [(0, 1), (2, 3)], "trimf": [(0, 1), (1, 2)], "smf": [(0, 1)],
             "zmf": [(0, 1)], "pimf": [(0, 1), (2, 3)]}.get(membership.shape, [])
    # the other shapes' widths are not positions, and are not tuned by default
    return [p[j] - p[i] for i, j in edges if p[j] > lo and p[i] < hi]


@dataclass(frozen=True)
class FreeParameters:
    """Which membership parameters of one regime may move, within which bounds.

    Parameters
    ----------
    regime : str
        Regime name.
    free : tuple of int
        Indices into the regime membership's ``params``.
    bounds : tuple of (low, high), optional
        One pair per free index, in the parameters' units (SI); by default
        :func:`default_bounds`. :class:`fuzzyship.config.TuneSpec` has the same fields
        and is accepted wherever this is.
    """

    regime: str
    free: tuple[int, ...]
    bounds: tuple[tuple[float, float], ...] | None = None


def default_bounds(membership, index: int, speed_range) -> tuple[float, float]:
    """Default tuning bounds of ``membership.params[index]``.

    Positions on the speed axis may move over the speed range, widths (Gaussian
    sigma, bell width) between 0.1 % of the range and the range, and sigmoid slopes
    and bell exponents by a factor of ten either way with their sign kept. The
    current value always lies inside.

    Parameters
    ----------
    membership : Membership
        The regime's membership shape.
    index : int
        Position of the parameter in ``membership.params``.
    speed_range : (float, float)
        The model's speed range ``(lo, hi)`` [m/s].

    Returns
    -------
    (float, float)
        Lower and upper bound, in the parameter's own unit ([m/s] for positions and
        widths, [s/m] for sigmoid slopes, [-] for bell exponents).
    """
    lo, hi = speed_range
    v = float(membership.params[index])
    role = SHAPES[membership.shape].param_roles[index]
    if role == "position":
        return (min(lo, v), max(hi, v))
    if role == "width":
        span = hi - lo
        return (min(1e-3 * span, v), max(span, v))
    a, b = v / 10.0, v * 10.0
    return (min(a, b), max(a, b))


@dataclass(frozen=True, eq=False)
class TuneReport:
    """Before/after figures of :func:`tune`.

    Attributes
    ----------
    objective : str
    unit : str
        Unit of :attr:`before` and :attr:`after` ('N' or 'm/s').
    before, after : float
        Objective of the model given and of the tuned one, in [N] or [m/s] (see
        :attr:`unit`); ``after <= before``.
    parameters_before, parameters_after : dict
        ``{regime: [params...]}`` [SI].
    nodes_before, nodes_after : dict
        ``{regime: [nodes...]}`` [m/s].
    evaluations : int
        Objective evaluations (including infeasible candidates).
    infeasible : int
        Candidates refused by the model's checks.
    iterations : int
        Powell sweeps done.
    message : str
        Why the search stopped.
    model_before, model_after : SurgeModel
    optimum : float
        Objective of the unrounded optimum, in [N] or [m/s] like :attr:`before`;
        :attr:`after` is that of the rounded, re-checked model written out
        (``after <= optimum * (1 + round_rtol)``).
    digits : int or None
        Significant digits the moved numbers were rounded to (in ``round_speed_unit``);
        None if nothing moved or rounding was off.
    helpful : bool
        False when tuning cannot help: nothing may move, or the gain is below
        ``min_gain``. ``fuzzyship tune`` then writes nothing unless ``--force``.
    verdict : str
        One sentence: why tuning helped or why it cannot (numbers in SI;
        :meth:`summary` shows them in its units).
    worst_point : tuple or None
        For a resistance tuning that cannot help: ``(error [N], speed [m/s], rule)``
        where the nominal resistance error peaks, ``rule`` the index of the rule that
        alone fires there, or None.
    """

    objective: str
    unit: str
    before: float
    after: float
    parameters_before: dict
    parameters_after: dict
    nodes_before: dict
    nodes_after: dict
    evaluations: int
    infeasible: int
    iterations: int
    message: str
    model_before: SurgeModel
    model_after: SurgeModel
    optimum: float = math.nan
    digits: int | None = None
    helpful: bool = True
    verdict: str = ""
    worst_point: tuple | None = None

    @property
    def improvement(self) -> float:
        """Relative reduction of the objective, ``1 - after/before`` [-]."""
        return 1.0 - self.after / self.before if self.before else 0.0

    def summary(self, speed_unit=("m/s", 1.0), force_unit=("N", 1.0)) -> str:
        """A few lines for a terminal: objective, worst band, changed parameters.

        Parameters
        ----------
        speed_unit, force_unit : (str, float)
            The units to show speeds and forces in, as ``(name, factor)`` with the
            factor in [m/s] and [N] per unit shown (a file's units; default SI), the
            verdict's too.
        """
        (sn, s), (fn, f) = speed_unit, force_unit
        shown, name = (f, fn) if self.unit == "N" else (s, sn) if self.unit == "m/s" else (
            1.0, self.unit)
        shapes = {r.name: r.membership.shape for r in self.model_before.regimes}

        def fmt(regime, values):
            return "[" + ", ".join(f"{v:.6g}" for v in
                                   params_in_unit(shapes[regime], values, s)) + "]"

        lines = [
            f"objective: {self.objective} [{name}]",
            f"  before {self.before / shown:.6g}, after {self.after / shown:.6g} "
            f"({100 * self.improvement:.3g} % lower), {self.evaluations} evaluations "
            f"({self.infeasible} infeasible)",
            f"  worst rule band before {self.model_before.worst_band / s:.4g} {sn}, "
            f"after {self.model_after.worst_band / s:.4g} {sn}; rules "
            f"{len(self.model_before.rules)} -> {len(self.model_after.rules)}",
        ]
        if self.digits is not None:
            lines.append(f"  moved numbers rounded to {self.digits} significant digit"
                         f"{'' if self.digits == 1 else 's'} (objective {self.after / shown:.6g}, "
                         f"unrounded optimum {self.optimum / shown:.6g})")
        inverse = "s/m" if s == 1.0 else f"1/({sn})" if "/" in sn else f"1/{sn}"
        lines.append(f"  membership params (speeds in {sn}, sigmoid slopes in {inverse}):")
        for regime, before in self.parameters_before.items():
            after = self.parameters_after[regime]
            mark = "" if list(before) != list(after) else " (unchanged)"
            lines.append(f"    {regime}: {fmt(regime, before)} -> {fmt(regime, after)}{mark}")
        verdict = self.verdict
        if self.worst_point is not None:  # its numbers in the units shown
            verdict = verdict.replace(
                _worst_point_note(self.model_after, self.worst_point),
                _worst_point_note(self.model_after, self.worst_point, speed_unit, force_unit))
        if verdict:
            lines.append(("verdict: " if self.helpful else "verdict: tuning cannot help: ")
                         + verdict)
        return "\n".join(lines)

    def plot(self, ax=None, **kwargs):
        """Before/after comparison; see :func:`fuzzyship.plot.plot_tuning`.

        Parameters
        ----------
        ax : matplotlib.axes.Axes or pair of Axes, optional
            Where to draw, as in :func:`fuzzyship.plot.plot_tuning`.
        **kwargs
            Passed to :func:`fuzzyship.plot.plot_tuning`.
        """
        from .plot import plot_tuning

        return plot_tuning(self, ax=ax, **kwargs)


# -- objectives -------------------------------------------------------------------


def _resistance_objective(model: SurgeModel) -> Callable[[SurgeModel], float]:
    lo, hi = model.speed_range
    grid = np.linspace(lo, hi, 2001)
    exact = model.curve(grid)

    def f(candidate: SurgeModel) -> float:
        # the nominal is exact at the rule nodes and errs most between them: sample
        # every cell, then refine the worst few by a bounded scalar search
        kinks = np.concatenate([[lo], candidate.table.kinks, [hi]])
        cells = kinks[:-1, None] + np.diff(kinks)[:, None] * _CELL_SAMPLES[None, :]
        err = np.abs(candidate.resistance(cells) - candidate.curve(cells))
        worst = max(float(np.max(np.abs(candidate.resistance(grid) - exact))),
                    float(np.max(err)))
        for j in np.argsort(np.max(err, axis=1))[-3:]:
            a, b = kinks[j], kinks[j + 1]
            found = optimize.minimize_scalar(
                lambda u: -abs(float(candidate.resistance(u)) - float(candidate.curve(u))),
                bounds=(a, b), method="bounded", options={"xatol": 1e-12 * max(1.0, b - a)})
            worst = max(worst, -float(found.fun))
        return worst

    return f


@dataclass(frozen=True, eq=False)
class _Case:
    """One manoeuvre prepared for repeated runs of candidate models: its output grid,
    its drive and the exact speed there."""

    name: str
    u0: float
    t: np.ndarray
    drive: Drive
    reference: np.ndarray


def _prepare_case(model: SurgeModel, manoeuvre, steps: int) -> _Case:
    t, given = manoeuvre.inputs(steps)
    if "shaft_speed" in given and model.propeller is None:
        raise ParameterError(
            f"manoeuvre {manoeuvre.name!r} gives a shaft speed but model {model.name!r} has "
            "no propeller"
        )
    drive = as_drive(model, given.get("thrust"), given.get("shaft_speed"), t, None)
    u0 = np.array([manoeuvre.u0])
    try:
        reference = reference_speed(model, drive, t, u0)[0]
    except DomainError as exc:
        raise DomainError(f"manoeuvre {manoeuvre.name!r}: the exact speed leaves the "
                          f"resistance curve's domain: {exc}") from None
    except ReferenceFailure as exc:  # the speed objective cannot go without it
        raise ReferenceFailure(
            f"manoeuvre {manoeuvre.name!r}: the speed objective needs its exact speed, and "
            f"{exc.reason}; tune with objective='resistance', or give manoeuvres the "
            "reference can follow") from None
    return _Case(manoeuvre.name, float(manoeuvre.u0), t, drive, reference)


def nominal_response(candidate: SurgeModel, case: _Case) -> np.ndarray:
    """Nominal speed [m/s] of ``candidate`` over ``case.t``, by the simulation engine."""
    speeds, _, _ = run_lines(candidate, case.drive, case.t, np.array([case.u0]), (0,))
    return speeds[0, 0]


def _speed_error(candidate: SurgeModel, case: _Case) -> float:
    """Worst ``|u_nom - u_exact|`` [m/s] over the case; inf if the run fails."""
    try:
        worst = float(np.max(np.abs(nominal_response(candidate, case) - case.reference)))
    except FuzzyshipError:
        return math.inf
    return worst if math.isfinite(worst) else math.inf


def _speed_objective(model: SurgeModel, manoeuvres, steps: int):
    from .manoeuvres import standard_manoeuvres

    manoeuvres = tuple(manoeuvres) if manoeuvres is not None else standard_manoeuvres(model)
    if not manoeuvres:
        raise ParameterError("the speed objective needs at least one manoeuvre")
    cases = [_prepare_case(model, m, steps) for m in manoeuvres]

    def f(candidate: SurgeModel) -> float:
        return max(_speed_error(candidate, case) for case in cases)

    f.cases = cases
    return f


def objective_function(model: SurgeModel, objective: str = "resistance", *,
                       manoeuvres=None, steps: int = 201) -> Callable[[SurgeModel], float]:
    """The objective as a function of a candidate model (see the module docstring).

    Parameters
    ----------
    model : SurgeModel
        Fixes the grid, the exact curve and (for ``'speed'``) the exact responses.
    objective : {'resistance', 'speed'}
    manoeuvres : sequence of Manoeuvre, optional
        For ``'speed'``; default :func:`~fuzzyship.manoeuvres.standard_manoeuvres`.
    steps : int
        For ``'speed'``: output samples per manoeuvre (plus corners); the integration
        steps are chosen by the engine's error control.
    """
    if objective == "resistance":
        return _resistance_objective(model)
    if objective == "speed":
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 2:
            raise ParameterError(f"steps must be an integer >= 2, got {steps!r}")
        return _speed_objective(model, manoeuvres, steps)
    raise ParameterError(f"objective must be one of {OBJECTIVES}, got {objective!r}")


# -- the search space ---------------------------------------------------------------


def _effective_support(membership, speed_range, grid) -> tuple[float, float]:
    """Where a membership fires on the speed range [m/s]: its support, clipped to the
    range; an infinite side (a smooth tail) ends where ``mu`` falls below ``_TAIL``."""
    lo, hi = speed_range
    s0, s1 = membership.support
    if not (math.isfinite(s0) and math.isfinite(s1)):
        fires = grid[membership(grid) > _TAIL]
        if fires.size:
            s0 = s0 if math.isfinite(s0) else float(fires[0])
            s1 = s1 if math.isfinite(s1) else float(fires[-1])
    return max(s0, lo), min(s1, hi)


def _peak(membership, grid) -> float:
    """Middle of the speeds where ``membership`` is largest [m/s]: the regime's place."""
    mu = membership(grid)
    top = grid[mu >= np.max(mu) - 1e-12]
    return 0.5 * float(top[0] + top[-1])


def regime_overlaps(model: SurgeModel) -> list[tuple[str, str, float, float]]:
    """Neighbouring regimes in speed order and the interval where both fire.

    Regimes are ordered by the middle of their peak; each consecutive pair that
    overlaps gives ``(left name, right name, low, high)`` [m/s], the intersection of
    their supports on the speed range (a smooth tail counts while ``mu > 1e-3``).

    Parameters
    ----------
    model : SurgeModel
        The model whose regimes are compared.

    Returns
    -------
    list of (str, str, float, float)
    """
    lo, hi = model.speed_range
    grid = np.union1d(np.linspace(lo, hi, 4001),
                      [b for r in model.regimes for b in r.membership.breakpoints
                       if lo <= b <= hi])
    ordered = sorted(model.regimes, key=lambda r: _peak(r.membership, grid))
    out = []
    for left, right in zip(ordered[:-1], ordered[1:], strict=True):
        a0, a1 = _effective_support(left.membership, model.speed_range, grid)
        b0, b1 = _effective_support(right.membership, model.speed_range, grid)
        low, high = max(a0, b0), min(a1, b1)
        if low < high:
            out.append((left.name, right.name, float(low), float(high)))
    return out


def _corner_indices(membership) -> list[int]:
    """Indices of the parameters that place a corner of the shape on the speed axis:
    the breakpoints of piecewise shapes, the centres of sigmoids (not the peak of a
    Gaussian or bell, which is where the regime is)."""
    roles = SHAPES[membership.shape].param_roles
    corners = set(membership.breakpoints)
    if membership.core is None:  # sigmoids: every position is a transition
        return [i for i, role in enumerate(roles) if role == "position"]
    return [i for i, (role, p) in enumerate(zip(roles, membership.params, strict=True))
            if role == "position" and p in corners]


def default_free(model: SurgeModel) -> list[FreeParameters]:
    """What :func:`tune` may move when ``free`` is not given.

    Only the membership corners (see :func:`regime_overlaps`) that lie inside the
    overlap of two neighbouring regimes move, and only within that overlap (the
    intersection, if a corner lies in two). The speeds where one regime alone fires
    keep their regime, so the regimes keep their meaning and their order. Regimes
    with no such corner are left out; the list may be empty.

    Parameters
    ----------
    model : SurgeModel
        The model to be tuned.

    Returns
    -------
    list of FreeParameters
    """
    overlaps = regime_overlaps(model)
    span = model.speed_range[1] - model.speed_range[0]
    slack = 1e-12 * span
    out = []
    for r in model.regimes:
        mine = [(low, high) for a, b, low, high in overlaps if r.name in (a, b)]
        free, bounds = [], []
        for idx in _corner_indices(r.membership):
            v = float(r.membership.params[idx])
            holding = [(low, high) for low, high in mine if low - slack <= v <= high + slack]
            if not holding:
                continue
            low = max(h[0] for h in holding)
            high = min(h[1] for h in holding)
            low, high = min(low, v), max(high, v)
            if low < high:
                free.append(idx)
                bounds.append((low, high))
        if free:
            out.append(FreeParameters(r.name, tuple(free), tuple(bounds)))
    return out


class _Space:
    """Start vector, bounds and the decoder from a vector to candidate regimes."""

    def __init__(self, model: SurgeModel, free: Sequence, tune_nodes: bool):
        self.model = model
        self.tune_nodes = tune_nodes
        by_name = {r.name: r for r in model.regimes}
        x0, bounds, slots = [], [], []
        seen = set()
        for spec in free:
            name = getattr(spec, "regime", None)
            if name not in by_name:
                raise ParameterError(
                    f"free parameters name regime {name!r}; the model has {list(by_name)}"
                )
            if name in seen:
                raise ParameterError(f"free parameters name regime {name!r} twice")
            seen.add(name)
            mf = by_name[name].membership
            indices = tuple(spec.free)
            if spec.bounds is not None and len(spec.bounds) != len(indices):
                raise ParameterError(
                    f"regime {name!r}: {len(indices)} free indices but {len(spec.bounds)} "
                    "bounds; give one (low, high) per free index"
                )
            for j, idx in enumerate(indices):
                if isinstance(idx, bool) or not isinstance(idx, (int, np.integer)) or not (
                        0 <= idx < len(mf.params)):
                    raise ParameterError(
                        f"regime {name!r}: free index {idx!r} is outside "
                        f"0..{len(mf.params) - 1} ({', '.join(mf.param_names)})"
                    )
                if spec.bounds is not None:
                    lo, hi = (float(b) for b in spec.bounds[j])
                else:
                    lo, hi = default_bounds(mf, idx, model.speed_range)
                value = mf.params[idx]
                if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                    raise ParameterError(
                        f"regime {name!r}: bounds of params[{idx}] must be finite with "
                        f"low < high, got {(lo, hi)!r}"
                    )
                if not lo <= value <= hi:
                    raise ParameterError(
                        f"regime {name!r}: bounds {(lo, hi)!r} of params[{idx}] "
                        f"({mf.param_names[idx]}) must contain its value {value!r}"
                    )
                x0.append(value)
                bounds.append((lo, hi))
                slots.append(("param", name, int(idx)))
        if tune_nodes:
            for r in model.regimes:
                nodes = model.regime_nodes(r.name)
                for k in range(1, len(nodes) - 1):
                    x0.append(nodes[k])
                    bounds.append((nodes[k - 1], nodes[k + 1]))
                    slots.append(("node", r.name, k))
        if not x0:
            raise ParameterError(
                "nothing to tune: no free parameters" + (
                    ", and no regime has an interior rule node to move" if tune_nodes
                    else " and tune_nodes is False"))
        self.x0 = np.array(x0, dtype=float)
        self.bounds = bounds
        lo, hi = model.speed_range
        narrowest = min((w for r in model.regimes
                         for w in _interior_ramps(r.membership, lo, hi)), default=math.inf)
        self.min_ramp = min(MIN_RAMP * (hi - lo), narrowest)
        self.slots = slots
        self._reach_memo: dict = {}

    def _reach(self, start: float, upper: float) -> float:
        """:func:`~fuzzyship.partition.reach` from ``start``, memoised against the top of
        the range: the band grows with the right end, so the reach below ``upper`` is
        ``min(reach to the top, upper)`` (equal to round-off)."""
        r = self._reach_memo.get(start)
        if r is None:
            if len(self._reach_memo) > 20_000:
                self._reach_memo.clear()
            m = self.model
            r = reach(m.curve, start, m.speed_range[1], m.tolerance)
            self._reach_memo[start] = r
        return min(r, upper)

    def _rule_nodes(self, lo: float, hi: float) -> tuple[float, ...]:
        """:func:`~fuzzyship.partition.rule_nodes` on ``[lo, hi]`` with memoised reaches
        (the same staggered construction), so that moving one end of a support costs
        almost nothing."""
        model = self.model
        if lo < 0.0 < hi:  # a node at rest, reached from it on both sides: as the model
            return tuple(float(x) for x in rule_nodes(model.curve, lo, hi, model.tolerance,
                                                      include=(0.0,)))
        draft = staggered_draft(model.curve, lo, hi, model.tolerance, reach_from=self._reach)
        # merged and completed like partition.rule_nodes: no near-duplicate nodes
        return tuple(float(x) for x in repair_nodes(model.curve, draft, model.tolerance))

    def _nodes(self, regime: Regime, membership) -> tuple[float, ...] | None:
        """Rule nodes of a candidate regime (the model's own when none were given)."""
        if regime.nodes is not None:
            return regime.nodes  # the user's nodes stay; a moved support is infeasible
        lo, hi = self.model.speed_range
        s0, s1 = membership.support
        a, b = max(s0, lo), min(s1, hi)
        if not a < b:
            return None  # SurgeModel reports it
        return self._rule_nodes(a, b)

    def regimes(self, x, *, final: bool = False) -> list[Regime]:
        model = self.model
        params = {r.name: list(r.membership.params) for r in model.regimes}
        nodes = {r.name: list(model.regime_nodes(r.name)) for r in model.regimes}
        for value, (kind, name, idx) in zip(x, self.slots, strict=True):
            (params if kind == "param" else nodes)[name][idx] = float(value)
        out = []
        lo, hi = model.speed_range
        for r in model.regimes:
            mf = r.membership.with_params(tuple(params[r.name]))
            if self.tune_nodes:
                s0, s1 = mf.support
                node_list = sorted(nodes[r.name])
                node_list[0], node_list[-1] = max(s0, lo), min(s1, hi)  # follow the support
                regime_nodes = tuple(node_list)
                if final and r.nodes is None and regime_nodes == model.regime_nodes(r.name):
                    regime_nodes = None  # unchanged: leave the choice to the model
            elif final:
                regime_nodes = r.nodes  # as given: None means "the model chooses"
            else:
                regime_nodes = self._nodes(r, mf)
            out.append(Regime(r.name, mf, regime_nodes))
        return out

    def candidate(self, x, *, final: bool = False) -> SurgeModel:
        m = self.model
        regimes = self.regimes(x, final=final)
        lo, hi = m.speed_range
        for r in regimes:
            # (a rounded number at the limit is not below it)
            narrow = [w for w in _interior_ramps(r.membership, lo, hi)
                      if w < self.min_ramp * (1.0 - 1e-9)]
            if narrow:  # infeasible for the search, as any model SurgeModel refuses
                raise ParameterError(
                    f"regime {r.name!r}: a ramp of {min(narrow):.3g} m/s, narrower than "
                    f"{self.min_ramp:.3g} m/s (tune.MIN_RAMP of the speed range)")
        return SurgeModel(
            mass=m.mass, curve=m.curve, speed_range=m.speed_range, tolerance=m.tolerance,
            regimes=regimes, added_mass=m.added_mass, name=m.name,
            propeller=m.propeller, uncertainty=m.uncertainty,
        )


# -- the optimizer -------------------------------------------------------------------


class _Budget(Exception):
    """The evaluation budget is spent."""


def _line_limits(z, d):
    """``(a_min, a_max)`` with ``z + a d`` inside the unit box."""
    lo, hi = -math.inf, math.inf
    for zi, di in zip(z, d, strict=True):
        if di > 0:
            lo, hi = max(lo, -zi / di), min(hi, (1.0 - zi) / di)
        elif di < 0:
            lo, hi = max(lo, (1.0 - zi) / di), min(hi, -zi / di)
    return lo, hi


def _safe_powell(value, z0, *, maxiter, ftol=1e-6, xtol=1e-4, callback=None):
    """Powell's conjugate-direction method in the unit box, with safeguarded lines.

    ``value(z)`` returns the objective or None for an infeasible point. scipy's
    bounded Powell moves to its line minimum even when that is worse than the start
    (it never compares with the current point), which strands it in an infeasible
    region of the membership parameters. Here a line step is taken only if it
    improves, and an infeasible point along a line counts as ``huge * (1 + |a|)``, so
    that the bounded Brent search of :func:`scipy.optimize.minimize_scalar` closes in
    on the current, feasible point rather than wandering. The current point is thus
    always feasible and the objective never rises.

    Returns ``(z, f, iterations, message)``.
    """
    z = np.array(z0, dtype=float)
    fz = value(z)
    n = len(z)
    directions = [np.eye(n)[i] for i in range(n)]

    def line(z, d, fz):
        a_min, a_max = _line_limits(z, d)
        if not a_min < a_max:
            return z, fz

        def g(a):
            v = value(z + a * d)
            return _INFEASIBLE * (1.0 + abs(a)) if v is None else v

        res = optimize.minimize_scalar(g, bounds=(a_min, a_max), method="bounded",
                                       options={"xatol": xtol})
        if res.fun < fz:
            return np.clip(z + res.x * d, 0.0, 1.0), float(res.fun)
        return z, fz

    iterations = 0
    message = f"stopped after maxiter = {maxiter} iterations"
    try:
        for iterations in range(1, maxiter + 1):
            z_start, f_start = z.copy(), fz
            drop, biggest = 0.0, 0
            for i, d in enumerate(directions):
                f_before = fz
                z, fz = line(z, d, fz)
                if f_before - fz > drop:
                    drop, biggest = f_before - fz, i
            # the step of the whole sweep as a new direction (Powell 1964)
            step = z - z_start
            if np.any(step):
                z, fz = line(z, step, fz)
                directions.pop(biggest)
                directions.append(step / np.max(np.abs(step)))
            if callback is not None:
                callback(iterations, fz)
            if 2.0 * (f_start - fz) <= ftol * (abs(f_start) + abs(fz)) + 1e-300:
                message = "converged: the last sweep changed the objective by < ftol"
                break
    except _Budget:
        message = "stopped: the evaluation budget is spent"
    return z, fz, iterations, message


def _round_significant(value: float, digits: int) -> float:
    """``value`` rounded to ``digits`` significant digits (the shortest decimal)."""
    if value == 0.0 or not math.isfinite(value):
        return value
    return float(f"{value:.{digits - 1}e}")


def _slot_kinds(space: _Space) -> list[str]:
    """What each search variable measures: 'speed', 'inverse' (1/speed) or 'none'."""
    by_name = {r.name: r for r in space.model.regimes}
    kinds = []
    for kind, name, idx in space.slots:
        if kind == "node":
            kinds.append("speed")
        else:
            role = SHAPES[by_name[name].membership.shape].param_roles[idx]
            kinds.append(PARAM_ROLES[role])
    return kinds


def _rounded(space, f_model, x_best, f_best, before, bounds, *, speed_unit, rtol):
    """The fewest significant digits (in ``speed_unit``) for the moved variables whose
    model is feasible, inside the bounds and within ``rtol`` of ``f_best``.

    Returns ``(tuned model, its objective, digits)``; digits None when nothing moved.
    A moved variable the objective does not feel (back at its start, the objective
    changes by at most 1e-9 of itself) goes back first: where the worst error lies
    elsewhere, a flat objective let a sigmoid's centre go from 4 to 5 for no gain.
    """
    limit = f_best * (1.0 + rtol) + 1e-300
    x_best = x_best.copy()
    for i in np.flatnonzero(x_best != space.x0):
        trial = x_best.copy()
        trial[i] = space.x0[i]
        try:
            value = f_model(space.candidate(trial, final=True))
        except FuzzyshipError:
            continue
        if math.isfinite(value) and value <= f_best * (1.0 + 1e-9) and value <= before:
            x_best = trial
    moved = x_best != space.x0
    if not np.any(moved):
        tuned = space.candidate(x_best, final=True)
        return tuned, float(f_model(tuned)), None
    shown = {"speed": lambda v: v / speed_unit, "inverse": lambda v: v * speed_unit,
             "none": lambda v: v}
    back = {"speed": lambda v: v * speed_unit, "inverse": lambda v: v / speed_unit,
            "none": lambda v: v}
    kinds = _slot_kinds(space)
    for digits in range(1, 18):
        x = x_best.copy()
        for i in np.flatnonzero(moved):
            x[i] = back[kinds[i]](_round_significant(shown[kinds[i]](float(x_best[i])),
                                                     digits))
        if np.any(x < bounds[:, 0]) or np.any(x > bounds[:, 1]):
            continue
        try:
            candidate = space.candidate(x, final=True)  # the model's checks, again
            value = f_model(candidate)
        except FuzzyshipError:
            continue
        if math.isfinite(value) and value <= limit and value <= before:
            return candidate, float(value), digits
    tuned = space.candidate(x_best, final=True)
    return tuned, float(f_model(tuned)), None


def _worst_point(model: SurgeModel) -> tuple:
    """``(error [N], speed [m/s], rule or None)``: where the nominal resistance error
    peaks, and the rule that alone fires there (then no membership can lower it)."""
    lo, hi = model.speed_range
    u = np.union1d(np.linspace(lo, hi, 2001), model.table.kinks)
    u = u[(u >= lo) & (u <= hi)]
    err = np.abs(model.resistance(u) - model.curve(u))
    k = int(np.argmax(err))
    weights = model.rule_weights(u[k : k + 1])[:, 0]
    alone = int(np.argmax(weights)) if np.max(weights) >= 1.0 - 1e-6 else None
    return float(err[k]), float(u[k]), alone


def _worst_point_note(model: SurgeModel, point: tuple, speed_unit=("m/s", 1.0),
                      force_unit=("N", 1.0)) -> str:
    """:func:`_worst_point` in words, in the given ``(name, factor)`` units."""
    (error, u, alone), (sn, s), (fn, f) = point, speed_unit, force_unit
    if alone is not None:
        return (f"the worst error, {error / f:.4g} {fn} at u = {u / s:.4g} {sn}, lies where "
                f"rule {alone} ({model.rules[alone].regime}) alone fires: it is set by that "
                "rule's lines, not by the memberships; a smaller tolerance (more rules) "
                "lowers it")
    return f"the worst error, {error / f:.4g} {fn}, is at u = {u / s:.4g} {sn}"


def tune(
    model: SurgeModel,
    objective: str = "resistance",
    *,
    free: Sequence[FreeParameters] | None = None,
    tune_nodes: bool = False,
    manoeuvres=None,
    steps: int = 201,
    maxiter: int = 20,
    max_evaluations: int | None = None,
    callback: Callable[[int, float], None] | None = None,
    min_gain: float = MIN_GAIN,
    round_rtol: float | None = ROUND_RTOL,
    round_speed_unit: float = 1.0,
    progress: bool = False,
) -> tuple[SurgeModel, TuneReport]:
    """Tune membership parameters of ``model``; return the tuned model and a report.

    Pure: nothing is read, written or printed (``fuzzyship tune`` loads the YAML with
    :func:`fuzzyship.config.load` and writes with :func:`fuzzyship.config.write_tuned`).

    Parameters
    ----------
    model : SurgeModel
    objective : {'resistance', 'speed'}
        What to minimise; see the module docstring.
    free : sequence of FreeParameters (or config.TuneSpec), optional
        Which parameters may move (indices into each regime's ``params``) and their
        bounds [SI]. By default (:func:`default_free`) only the membership corners
        inside the overlap of two neighbouring regimes, each within that overlap, so
        that every regime keeps its meaning and the regimes their order. Parameters
        not listed never change.
    tune_nodes : bool
        Also move the interior rule nodes, each between its neighbours; the end nodes
        follow the regime's support. Candidates whose rules break the tolerance are
        infeasible. With free parameters too, the search runs in two stages: the
        memberships first (their nodes rebuilt for each candidate, as without
        ``tune_nodes``), then nodes and memberships together from that optimum, so it
        is never worse than the first; each stage has ``maxiter`` and
        ``max_evaluations``, and the report counts both. The tuned regimes then carry
        explicit nodes.
    manoeuvres : sequence of Manoeuvre, optional
        For ``objective='speed'``; default the standard set.
    steps : int
        For ``objective='speed'``: samples per manoeuvre (see :func:`objective_function`).
    maxiter : int
        Powell iterations (each is one line search per free variable).
    max_evaluations : int, optional
        Cap on objective evaluations; default ``100 * (number of variables) + 200``.
    callback : callable, optional
        ``callback(iteration, best_objective)`` after each Powell iteration (progress);
        the search may stop before ``maxiter`` (``report.iterations`` says when).
    min_gain : float
        Smallest relative gain ``1 - after/before`` [-] that counts as helpful
        (default :data:`MIN_GAIN`, 1 %); below it ``report.helpful`` is False.
    round_rtol : float or None
        Round the moved numbers to the fewest significant digits whose model (rebuilt
        and checked like any candidate) keeps the objective within this relative
        tolerance [-] of the unrounded optimum, and never above ``before`` (default
        :data:`ROUND_RTOL`, 0.1 %). None keeps every digit.
    round_speed_unit : float
        The unit [m/s] in which speeds are rounded: that of the file the numbers go to,
        e.g. :data:`fuzzyship.config.KNOT` (default 1.0, m/s). Sigmoid slopes are
        rounded in its inverse.
    progress : bool
        A tqdm bar on stderr (:func:`fuzzyship.progress.progress_bar`) that counts the
        Powell iterations, at most ``maxiter`` per stage, and shows the best objective so
        far (``callback`` is still called).

    Returns
    -------
    tuned : SurgeModel
        Never worse than ``model`` in the objective.
    report : TuneReport
    """
    arguments = dict(locals())  # the parameters alone, for the call under a bar
    if objective not in OBJECTIVES:
        raise ParameterError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
    if not isinstance(progress, (bool, np.bool_)):
        raise ParameterError(f"progress must be True or False, got {progress!r}")
    if isinstance(maxiter, bool) or not isinstance(maxiter, int) or maxiter < 1:
        raise ParameterError(f"maxiter must be an integer >= 1, got {maxiter!r}")
    if max_evaluations is not None and (
            isinstance(max_evaluations, bool) or not isinstance(max_evaluations, int)
            or max_evaluations < 1):
        raise ParameterError(f"max_evaluations must be an integer >= 1, got {max_evaluations!r}")
    if not (isinstance(min_gain, (int, float)) and 0.0 <= min_gain < 1.0):
        raise ParameterError(f"min_gain must be a fraction in [0, 1), got {min_gain!r}")
    if round_rtol is not None and not (isinstance(round_rtol, (int, float))
                                       and 0.0 <= round_rtol < 1.0):
        raise ParameterError(f"round_rtol must be None or a fraction in [0, 1), got "
                             f"{round_rtol!r}")
    if not (isinstance(round_speed_unit, (int, float)) and math.isfinite(round_speed_unit)
            and round_speed_unit > 0):
        raise ParameterError(f"round_speed_unit must be a speed > 0 [m/s], got "
                             f"{round_speed_unit!r}")
    if progress:  # the same call under a bar, every argument passed on
        bar = progress_bar(True, total=maxiter * (2 if tune_nodes else 1),
                           desc=f"tune ({objective}), Powell iterations", unit="it")

        def tick(iteration, best_objective):
            bar.update(1)
            bar.set_postfix(objective=f"{best_objective:.4g}")
            if callback is not None:
                callback(iteration, best_objective)

        try:
            return tune(**{**arguments, "callback": tick, "progress": False})
        finally:
            bar.close()
    by_default = free is None
    free = list(free) if free is not None else default_free(model)
    f_model = objective_function(model, objective, manoeuvres=manoeuvres, steps=steps)
    before = f_model(model)
    unit = "N" if objective == "resistance" else "m/s"

    def make_report(tuned, after, optimum, digits, evaluations, infeasible, iterations,
                    message):
        gain = 1.0 - after / before if before else 0.0
        worst = None
        if by_default and not free and not tune_nodes:
            helpful, verdict = False, (
                "no membership corner lies in an overlap of neighbouring regimes, so "
                "nothing may move without changing what a regime means; give free= (or "
                "tune: keys in the YAML) to choose what moves")
        elif gain < min_gain:
            helpful = False
            verdict = (f"the objective fell by {100 * gain:.2g} %, below the "
                       f"{100 * min_gain:g} % that counts as a gain")
            if objective == "resistance":
                worst = _worst_point(tuned)
                verdict += "; " + _worst_point_note(tuned, worst)
        else:
            helpful = True
            verdict = f"the objective fell by {100 * gain:.3g} %"
        return TuneReport(
            objective=objective, unit=unit, before=before, after=after,
            parameters_before={r.name: list(r.membership.params) for r in model.regimes},
            parameters_after={r.name: list(r.membership.params) for r in tuned.regimes},
            nodes_before={r.name: list(model.regime_nodes(r.name)) for r in model.regimes},
            nodes_after={r.name: list(tuned.regime_nodes(r.name)) for r in tuned.regimes},
            evaluations=evaluations, infeasible=infeasible, iterations=iterations,
            message=message, model_before=model, model_after=tuned, optimum=optimum,
            digits=digits, helpful=helpful, verdict=verdict, worst_point=worst,
        )

    if by_default and not free and not tune_nodes:
        return model, make_report(model, before, before, None, 0, 0, 0,
                                  "nothing to move: no corner in an overlap")
    space = _Space(model, free, tune_nodes)
    best = {"x": space.x0.copy(), "f": before}
    counts = {"evaluations": 0, "infeasible": 0}
    stages = 0
    from_first = None  # the first stage's (model, report) when the second starts there
    if tune_nodes and free:
        # The model's own nodes pack every cell to the tolerance, so moving a node or
        # a support end alone is almost always infeasible: the joint search used to end
        # where it began. Tune the memberships first, their nodes rebuilt for each
        # candidate, then the nodes (and the memberships again) from that optimum,
        # within the first search's bounds: never worse than memberships alone.
        fixed = [FreeParameters(spec.regime, tuple(spec.free), tuple(
            space.bounds[k] for k, slot in enumerate(space.slots)
            if slot[0] == "param" and slot[1] == spec.regime)) for spec in free]
        # rounded as the result will be: the second stage rounds only what it moves
        first, first_report = tune(
            model, objective, free=fixed, manoeuvres=manoeuvres, steps=steps,
            maxiter=maxiter, max_evaluations=max_evaluations, callback=callback,
            min_gain=min_gain, round_rtol=round_rtol, round_speed_unit=round_speed_unit)
        counts["evaluations"] += first_report.evaluations
        counts["infeasible"] += first_report.infeasible
        stages = first_report.iterations
        if first_report.after < before:
            space = _Space(first, fixed, tune_nodes)
            best = {"x": space.x0.copy(), "f": first_report.after}
            from_first = (first, first_report)

    lower = np.array([b[0] for b in space.bounds])
    upper = np.array([b[1] for b in space.bounds])
    width = upper - lower
    budget = max_evaluations or 100 * len(space.x0) + 200

    spent = counts["evaluations"]  # by the first stage, which had its own budget

    def value(z):
        """Objective at unit-box point ``z``; None where the model refuses it."""
        if counts["evaluations"] - spent >= budget:
            raise _Budget
        counts["evaluations"] += 1
        x = np.clip(lower + np.clip(z, 0.0, 1.0) * width, lower, upper)
        try:
            v = f_model(space.candidate(x))
        except FuzzyshipError:
            v = math.nan
        if not math.isfinite(v):
            counts["infeasible"] += 1
            return None
        if v < best["f"]:
            best.update(x=x, f=v)
        return v

    z0 = (space.x0 - lower) / width
    start = best["f"]
    _, _, iterations, message = _safe_powell(
        lambda z: start if np.array_equal(z, z0) else value(z), z0, maxiter=maxiter,
        callback=callback)
    iterations += stages
    tuned, after, optimum, digits = model, before, before, None
    if from_first is not None and np.array_equal(best["x"], space.x0):
        # the second stage moved nothing: the first stage's rounded model is the result,
        # with its digits and its unrounded optimum
        first, first_report = from_first
        return first, make_report(first, first_report.after, first_report.optimum,
                                  first_report.digits, counts["evaluations"],
                                  counts["infeasible"], iterations, message)
    if best["f"] < before:
        optimum = best["f"]
        if round_rtol is None:
            tuned = space.candidate(best["x"], final=True)
            after = f_model(tuned)
        else:
            tuned, after, digits = _rounded(space, f_model, best["x"], optimum, before,
                                            np.array(space.bounds, dtype=float),
                                            speed_unit=float(round_speed_unit),
                                            rtol=float(round_rtol))
        if not after <= before:  # pragma: no cover - guards the never-worse promise
            tuned, after, digits = model, before, None
    return tuned, make_report(tuned, after, optimum, digits, counts["evaluations"],
                              counts["infeasible"], iterations, message)


callable_module(__name__, tune)  # fs.tune(...) and fs.tune.<name> both work (api.py)
