"""Scalar path: one ``step`` or ``derivative`` call on plain floats, and memberships.

Baselines in the same process:

* for ``model.step(float, float, 1.0)``: a hand-written classical RK4 step in plain
  Python floats on the *exact* ODE ``m du/dt = T - R(u)``, with ``R`` hand-coded from
  the curve's parameters (``PowerLaw.coefficient``/``.exponent`` or
  ``PolynomialResistance.coefficients``; ``math``, no numpy) and the same number of
  sub-steps fuzzyship takes for ``dt`` (``ceil(dt a_max / (0.1 m))``, ``a_max`` the
  steepest rule slope) — what a user would write instead of calling the library;
* ``model.step_shaft_speed`` beside it: the nominal's one compiled step, and a bound's
  general path;
* scikit-fuzzy's ``trapmf`` on a 1-element array (what a naive plant would call per
  membership), and the model's own vectorised path on 0-d arrays.

Medians of 15 x 2,000 calls, container ship. Target: ``model.step(float, float, 1.0)``
at a median of at most 1 us, and no slower than the hand-written RK4.

    python benchmarks/scalar.py
    python benchmarks/scalar.py --quick
"""

from __future__ import annotations

import math

import numpy as np
import skfuzzy
from _common import CONTAINER, NEW_API_MISSING, fuzzyship_errors, machine, median_call, parser

from fuzzyship.config import load_model


def substeps(model, dt: float) -> int:
    """fuzzyship's sub-step count for a step of ``dt`` [s]: ``dt a_max / m <= 0.1``."""
    a_max = model.table.max_slope  # the steepest rule's slope
    return max(1, math.ceil(dt * a_max / (0.1 * model.total_mass)))


def hand_rk4(curve, mass: float, ns: int):
    """``step(u, thrust, dt)``: ``ns`` RK4 sub-steps on the exact ODE, plain floats."""
    m = float(mass)
    if hasattr(curve, "exponent"):  # PowerLaw: R = c sign(u) |u|**p
        c, p = float(curve.coefficient), float(curve.exponent)
        if p == 2.0:
            def resistance(u):
                return c * u * abs(u)
        else:
            def resistance(u):
                return math.copysign(c * abs(u) ** p, u)
    elif hasattr(curve, "coefficients"):  # PolynomialResistance: sum c_k |u|**(k-1) u
        coefs = tuple(float(c) for c in reversed(curve.coefficients))

        def resistance(u):
            a = abs(u)
            total = 0.0
            for c in coefs:  # Horner in |u|
                total = (total + c) * a
            return math.copysign(total, u)
    else:
        raise SystemExit(f"no hand-coded resistance for {curve!r}")
    if ns == 1 and hasattr(curve, "exponent") and curve.exponent == 2.0:
        c = float(curve.coefficient)

        def step(u, thrust, dt):  # the common case, inlined
            hm = dt / m
            k1 = thrust - c * u * abs(u)
            v = u + 0.5 * hm * k1
            k2 = thrust - c * v * abs(v)
            v = u + 0.5 * hm * k2
            k3 = thrust - c * v * abs(v)
            v = u + hm * k3
            k4 = thrust - c * v * abs(v)
            return u + hm / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

        return step

    def step(u, thrust, dt):
        hm = dt / ns / m
        for _ in range(ns):
            k1 = thrust - resistance(u)
            k2 = thrust - resistance(u + 0.5 * hm * k1)
            k3 = thrust - resistance(u + 0.5 * hm * k2)
            k4 = thrust - resistance(u + hm * k3)
            u = u + hm / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return u

    return step


def main():
    ap = parser(__doc__)
    ap.add_argument("--number", type=int, default=2_000, help="calls per timing batch")
    ap.add_argument("--repeat", type=int, default=15, help="timing batches (median taken)")
    ap.add_argument("--dt", type=float, default=1.0, help="step length [s]")
    args = ap.parse_args()
    if args.quick:
        args.number, args.repeat = 200, 3

    model = load_model(CONTAINER)
    dt = args.dt
    ns = substeps(model, dt)
    rk4 = hand_rk4(model.curve, model.total_mass, ns)

    def median(fn):
        return median_call(fn, args.number, args.repeat)

    x1 = np.array([6.0])
    t_hand = median(lambda: rk4(6.0, 1e5, dt))
    t_trapmf = median(lambda: skfuzzy.trapmf(x1, [0.0, 0.0, 5.0, 8.0]))
    print(f"machine: {machine()}")
    print(f"model: {model.name}, {len(model.rules)} rules; curve {model.curve!r}; dt = {dt:g} s "
          f"is {ns} RK4 sub-step(s)")
    print(f"{'hand RK4 on the exact ODE, plain floats (baseline)':<52s} {t_hand * 1e6:8.3f} us")
    print(f"{'skfuzzy.trapmf, 1-element array (baseline)':<52s} {t_trapmf * 1e6:8.3f} us")

    from fuzzyship.membership import Membership

    u0 = np.array(6.0)
    rows = [
        ("Membership.__call__, 1-element array",
         lambda: Membership("trapmf", (0.0, 0.0, 5.0, 8.0)), lambda mf: mf(x1)),
        ("Membership.scalar(float)",
         lambda: Membership("trapmf", (0.0, 0.0, 5.0, 8.0)), lambda mf: mf.scalar(6.0)),
        ("model.derivative, 0-d arrays (vector path)",
         None, lambda _: model.derivative(0.0, u0, np.array(1e5))),
        ("model.derivative(t, float, float)", None, lambda _: model.derivative(0.0, 6.0, 1e5)),
        ("model.step, 0-d arrays (vector path)",
         None, lambda _: model.step(u0, np.array(1e5), dt)),
        (f"model.step(float, float, {dt!r})", None, lambda _: model.step(6.0, 1e5, dt)),
        # a shaft-speed plant (2 rev/s): one compiled step, and the general path of a bound
        (f"model.step_shaft_speed(float, float, {dt!r})",
         None, lambda _: model.step_shaft_speed(6.0, 2.0, dt)),
        (f"model.step_shaft_speed(..., {dt!r}, 'upper_bound')",
         None, lambda _: model.step_shaft_speed(6.0, 2.0, dt, "upper_bound")),
    ]
    t_step = None
    for name, make, call in rows:
        try:
            obj = make() if make else None
            call(obj)
            sec = median(lambda obj=obj, call=call: call(obj))
        except fuzzyship_errors() as exc:
            print(NEW_API_MISSING.format(f"{name}: {type(exc).__name__}: {exc}"))
            continue
        line = f"{name:<52s} {sec * 1e6:8.3f} us   {t_trapmf / sec:6.1f}x vs skfuzzy.trapmf"
        if name.startswith("model.step(float"):
            t_step = sec
            line += f", {t_hand / sec:.2f}x vs hand RK4"
        print(line)
    if t_step is not None:
        u_fs, u_hand = model.step(6.0, 1e5, dt), rk4(6.0, 1e5, dt)
        print(f"one step from 6 m/s at 1e5 N: fuzzyship (TS model) {u_fs:.9f}, hand RK4 (exact "
              f"curve) {u_hand:.9f} m/s")
        verdict = "met" if t_step <= 1e-6 and t_step <= t_hand else "NOT met"
        print(f"target: model.step median <= 1 us and <= hand RK4 ({t_hand * 1e6:.3f} us): "
              f"{verdict}")


if __name__ == "__main__":
    main()
