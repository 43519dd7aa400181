"""Tune membership parameters (and optionally rule nodes) with ``scipy.optimize``.

Objectives (``objective=``):

``"resistance"``
    Worst-case nominal resistance error ``max_u |R_nom(u) - R(u)|`` [N] over the
    speed range (a dense grid).
``"speed"``
    Worst-case speed error ``max_t |u_nom(t) - u_exact(t)|`` [m/s] over a set of
    manoeuvres (by default :func:`~fuzzyship.manoeuvres.standard_manoeuvres`:
    acceleration from rest, steps between the regimes and a zero-thrust stop). The
    exact non-linear responses do not depend on the memberships and are computed once.

Every candidate is built through :class:`~fuzzyship.model.SurgeModel` itself, so a
tuned model passes the same checks as a hand-written one: valid memberships, weights
that sum to one, rule intervals that cover the supports of their weights, and bands
within the tolerance. Candidates that fail those checks are simply infeasible.
The optimizer is bounded Powell (derivative-free, since both objectives are maxima).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from .errors import FuzzyshipError, ParameterError
from .model import Regime, SurgeModel

__all__ = ["tune", "TuneReport", "FreeParameters", "objective_function", "OBJECTIVES"]

OBJECTIVES = ("resistance", "speed")
_INFEASIBLE = 1e30


@dataclass(frozen=True)
class FreeParameters:
    """Which membership parameters of one regime may move, within which bounds."""

    regime: str
    free: tuple[int, ...]
    bounds: tuple[tuple[float, float], ...] | None = None


@dataclass(frozen=True, eq=False)
class TuneReport:
    """Before/after figures of :func:`tune`."""

    objective: str
    unit: str
    before: float
    after: float
    parameters_before: dict
    parameters_after: dict
    evaluations: int
    success: bool
    message: str
    model_before: SurgeModel
    model_after: SurgeModel

    @property
    def improvement(self) -> float:
        """Relative reduction of the objective, ``1 - after/before`` [-]."""
        return 1.0 - self.after / self.before if self.before else 0.0

    def summary(self) -> str:
        lines = [
            f"objective: {self.objective} [{self.unit}]",
            f"  before {self.before:.6g}, after {self.after:.6g} "
            f"({100 * self.improvement:.1f} % lower), {self.evaluations} evaluations",
            f"  worst rule band before {self.model_before.worst_band:.4g} m/s, "
            f"after {self.model_after.worst_band:.4g} m/s",
        ]
        for name, before in self.parameters_before.items():
            after = self.parameters_after[name]
            lines.append(f"  {name}: {list(np.round(before, 6))} -> {list(np.round(after, 6))}")
        return "\n".join(lines)

    def plot(self, ax=None, **kwargs):
        """Before/after comparison; see :func:`fuzzyship.plot.plot_tuning`."""
        from .plot import plot_tuning

        return plot_tuning(self, ax=ax, **kwargs)


def _resistance_objective(model_grid):
    grid, exact = model_grid

    def f(model: SurgeModel) -> float:
        return float(np.max(np.abs(model.resistance(grid) - exact)))

    return f


def _speed_objective(model: SurgeModel, manoeuvres, steps):
    from .manoeuvres import standard_manoeuvres

    manoeuvres = tuple(manoeuvres) if manoeuvres is not None else standard_manoeuvres(model)
    cases = []
    for m in manoeuvres:
        t, inputs = m.inputs(steps)
        ref = model.simulate(t=t, u0=m.u0, reference=True, **inputs).reference
        cases.append((t, m.u0, inputs, ref))

    def f(candidate: SurgeModel) -> float:
        from .simulate import nominal_only

        worst = 0.0
        for t, u0, inputs, ref in cases:
            nominal = nominal_only(candidate, t=t, u0=u0, **inputs)
            worst = max(worst, float(np.max(np.abs(nominal - ref))))
        return worst

    return f


def objective_function(model: SurgeModel, objective: str = "resistance", *,
                       manoeuvres=None, steps: int = 301) -> Callable[[SurgeModel], float]:
    """The objective as a function of a candidate model (see the module docstring)."""
    if objective == "resistance":
        lo, hi = model.speed_range
        grid = np.linspace(lo, hi, 2001)
        return _resistance_objective((grid, model.curve(grid)))
    if objective == "speed":
        return _speed_objective(model, manoeuvres, steps)
    raise ParameterError(f"objective must be one of {OBJECTIVES}, got {objective!r}")


def _default_free(model: SurgeModel) -> list[FreeParameters]:
    return [FreeParameters(r.name, tuple(range(len(r.membership.params)))) for r in model.regimes]


def _layout(model: SurgeModel, free: Sequence[FreeParameters], tune_nodes: bool):
    """Start vector, bounds and a decoder from vector to candidate regimes."""
    by_name = {r.name: r for r in model.regimes}
    lo, hi = model.speed_range
    x0, bounds, slots = [], [], []
    for spec in free:
        if spec.regime not in by_name:
            raise ParameterError(
                f"free parameters name regime {spec.regime!r}; the model has {list(by_name)}"
            )
        params = by_name[spec.regime].membership.params
        for j, idx in enumerate(spec.free):
            if not 0 <= idx < len(params):
                raise ParameterError(
                    f"regime {spec.regime!r}: free index {idx} is outside 0..{len(params) - 1}"
                )
            b = spec.bounds[j] if spec.bounds else (lo, hi)
            x0.append(min(max(params[idx], b[0]), b[1]))
            bounds.append(b)
            slots.append(("param", spec.regime, idx))
    if tune_nodes:
        for rule_regime in model.regimes:
            nodes = model.regime_nodes(rule_regime.name)
            for k in range(1, len(nodes) - 1):
                x0.append(nodes[k])
                bounds.append((nodes[k - 1], nodes[k + 1]))
                slots.append(("node", rule_regime.name, k))
    if not x0:
        raise ParameterError("nothing to tune: no free parameters and tune_nodes is False")

    def decode(x) -> list[Regime]:
        params = {r.name: list(r.membership.params) for r in model.regimes}
        nodes = {r.name: (list(model.regime_nodes(r.name)) if tune_nodes else None)
                 for r in model.regimes}
        for value, (kind, name, idx) in zip(x, slots):
            (params if kind == "param" else nodes)[name][idx] = float(value)
        out = []
        for r in model.regimes:
            mf = r.membership.with_params(tuple(params[r.name]))
            node_list = nodes[r.name]
            if node_list is not None:
                node_list = tuple(sorted(node_list))
            out.append(Regime(r.name, mf, node_list if tune_nodes else None))
        return out

    return np.array(x0, dtype=float), bounds, decode


def _candidate(model: SurgeModel, regimes) -> SurgeModel:
    return dataclasses.replace(model, regimes=tuple(regimes))


def tune(
    model: SurgeModel,
    objective: str = "resistance",
    *,
    free: Sequence[FreeParameters] | None = None,
    tune_nodes: bool = False,
    manoeuvres=None,
    maxiter: int = 60,
    callback: Callable | None = None,
) -> tuple[SurgeModel, TuneReport]:
    """Tune membership parameters of ``model``; return the tuned model and a report.

    Parameters
    ----------
    model : SurgeModel
    objective : {'resistance', 'speed'}
        What to minimise; see the module docstring.
    free : sequence of FreeParameters, optional
        Which parameters may move (indices into each regime's ``params``) and their
        bounds [m/s]; by default every parameter, bounded by the speed range.
    tune_nodes : bool
        Also move the interior rule nodes (each between its neighbours). Candidates
        whose rules break the tolerance are infeasible.
    manoeuvres : sequence of Manoeuvre, optional
        For ``objective='speed'``; default the standard set.
    maxiter : int
        Powell iterations.
    callback : callable, optional
        Called after each iteration (for progress bars).
    """
    if objective not in OBJECTIVES:
        raise ParameterError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
    if isinstance(maxiter, bool) or not isinstance(maxiter, int) or maxiter < 1:
        raise ParameterError(f"maxiter must be an integer >= 1, got {maxiter!r}")
    free = list(free) if free is not None else _default_free(model)
    x0, bounds, decode = _layout(model, free, tune_nodes)
    f_model = objective_function(model, objective, manoeuvres=manoeuvres)
    evaluations = 0
    best = {"x": x0, "f": f_model(model)}

    def f(x):
        nonlocal evaluations
        evaluations += 1
        try:
            value = f_model(_candidate(model, decode(x)))
        except FuzzyshipError:
            return _INFEASIBLE
        if not math.isfinite(value):
            return _INFEASIBLE
        if value < best["f"]:
            best.update(x=np.array(x), f=value)
        return value

    res = optimize.minimize(
        f, x0, method="Powell", bounds=bounds,
        options={"maxiter": maxiter, "xtol": 1e-6, "ftol": 1e-9},
        callback=(lambda xk: callback(xk)) if callback else None,
    )
    tuned = _candidate(model, decode(best["x"]))
    before = {r.name: list(r.membership.params) for r in model.regimes}
    after = {r.name: list(r.membership.params) for r in tuned.regimes}
    report = TuneReport(
        objective=objective,
        unit="N" if objective == "resistance" else "m/s",
        before=f_model(model),
        after=best["f"],
        parameters_before=before,
        parameters_after=after,
        evaluations=evaluations,
        success=bool(res.success),
        message=str(res.message),
        model_before=model,
        model_after=tuned,
    )
    return tuned, report


def tune_file(config, output, *, objective="resistance", tune_nodes=False, maxiter=60,
              callback=None) -> TuneReport:
    """Tune the regimes a YAML file marks with ``tune:`` and write ``output``.

    The tuned file is the input file with only the tuned numbers replaced, so its
    comments and key order stay as the user wrote them.
    """
    from .config import load_config, model_from_dict, write_tuned

    data = load_config(config)
    loaded = model_from_dict(data, file=config)
    free = [FreeParameters(s.regime, s.free, s.bounds) for s in loaded.tune] or None
    tuned, report = tune(loaded.model, objective, free=free, tune_nodes=tune_nodes,
                         manoeuvres=loaded.manoeuvres or None, maxiter=maxiter,
                         callback=callback)
    write_tuned(config, output, tuned)
    return report
