"""Scalar path: one ``derivative`` or ``step`` call, and membership evaluation.

Baselines in the same process: scikit-fuzzy's ``trapmf`` on a 1-element array (what a
naive plant would call per membership), and the model's own vectorised path on a
0-d array. Target: a median of at most 5 us per ``step`` or ``derivative`` call.

    python benchmarks/scalar.py
"""

from __future__ import annotations

import numpy as np
import skfuzzy
from _common import CONTAINER, machine, median_call

from fuzzyship.config import load_model
from fuzzyship.membership import Membership


def main():
    model = load_model(CONTAINER)
    mf = Membership("trapmf", (0.0, 0.0, 5.0, 8.0))
    x1 = np.array([6.0])
    u0 = np.array(6.0)
    rows = [
        ("skfuzzy.trapmf, 1-element array (baseline)",
         median_call(lambda: skfuzzy.trapmf(x1, [0.0, 0.0, 5.0, 8.0]))),
        ("Membership.__call__, 1-element array", median_call(lambda: mf(x1))),
        ("Membership.scalar(float)", median_call(lambda: mf.scalar(6.0))),
        ("model.derivative, 0-d arrays (vector path)",
         median_call(lambda: model.derivative(0.0, u0, np.array(1e5)))),
        ("model.derivative(t, float, float)", median_call(lambda: model.derivative(0.0, 6.0, 1e5))),
        ("model.step, 0-d arrays (vector path)",
         median_call(lambda: model.step(u0, np.array(1e5), 1.0))),
        ("model.step(float, float, dt=1.0)", median_call(lambda: model.step(6.0, 1e5, 1.0))),
    ]
    base = rows[0][1]
    print(f"machine: {machine()}")
    print(f"model: {model.name}, {len(model.rules)} rules")
    for name, sec in rows:
        print(f"{name:<48s} {sec * 1e6:8.2f} us   {base / sec:6.1f}x vs skfuzzy.trapmf")


if __name__ == "__main__":
    main()
