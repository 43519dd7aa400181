"""Scaling: cost per step against the number of rules, scenarios and steps.

Rules are set by giving each regime explicit nodes (and a tolerance large enough to
accept them), from 2 to 64 rules in all. Only the two hats that overlap a speed are
evaluated, so the cost should be nearly flat in the rule count; it should grow
linearly with scenarios and with steps. Ratios are against the smallest case, measured
in the same process.

    python benchmarks/scaling.py
"""

from __future__ import annotations

import warnings

import numpy as np
from _common import machine, timed

from fuzzyship import PowerLaw, blend
from fuzzyship.membership import Membership
from fuzzyship.model import Regime, SurgeModel


def model_with_rules(n_rules: int) -> SurgeModel:
    per = max(n_rules // 2, 1)
    man = Membership("trapmf", (0.0, 0.0, 5.0, 8.0))
    sea = Membership("trapmf", (5.0, 8.0, 17.0, 17.0))
    regimes = []
    for mf, (a, b) in ((man, (0.0, 8.0)), (sea, (5.0, 17.0))):
        nodes = tuple(np.linspace(a, b, per + 1)) if per > 1 else None
        regimes.append(Regime(f"r{len(regimes)}", mf, nodes))
    return SurgeModel(mass=22.4e6, curve=PowerLaw(6632.8, 2.0), speed_range=(0.0, 17.0),
                      tolerance=100.0, regimes=regimes)


def run(model, n, steps, horizon=1000.0):
    rng = np.random.default_rng(1)
    t = np.linspace(0.0, horizon, steps)
    u0 = rng.uniform(0.0, 14.0, n)
    thrust = rng.uniform(0.0, 1.3e6, n)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        lines = np.array([[0], [1], [2]])
        return timed(lambda: blend.evaluate(model.table, np.tile(u0, (3, 1)), lines), 5), \
            timed(lambda: model.simulate(thrust, t, u0), 1)


def main():
    print(f"machine: {machine()}")
    print("rules  blend of 3x1000 speeds [us]  ratio")
    base = None
    for n_rules in (2, 4, 8, 16, 32, 64):
        model = model_with_rules(n_rules)
        blend, _ = run(model, 1000, 2)
        base = base or blend
        print(f"{len(model.rules):5d}  {blend * 1e6:26.1f}  {blend / base:5.2f}")
    model = model_with_rules(16)
    print("scenarios  steps  simulate [s]  per scenario-step [us]")
    for n, steps in ((1000, 500), (2000, 500), (4000, 500), (1000, 1000), (1000, 2000)):
        _, sim = run(model, n, steps)
        print(f"{n:9d}  {steps:5d}  {sim:12.3f}  {sim / (n * steps) * 1e6:22.3f}")


if __name__ == "__main__":
    main()
