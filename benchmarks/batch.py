"""Batch throughput: many scenarios x many time steps, with nominal, lower and upper.

Baseline, in the same process: a loop of ``scipy.integrate.solve_ivp`` (RK45,
rtol 1e-9) on the exact non-linear model, nominal only, on a subset of the same
scenarios (its cost is linear in the scenario count, so it is scaled up). A second
comparison runs python-control's ``input_output_response`` on the ``nlsys`` adapter.

Accuracy is measured, not assumed: each method's speeds are compared with a tight
solve (DOP853, rtol 1e-12) of the model it integrates.

    python benchmarks/batch.py                   # 10,000 scenarios x 2,000 steps
    python benchmarks/batch.py --scenarios 1000  # quicker
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np
from _common import CONTAINER, machine, timed
from scipy.integrate import solve_ivp

from fuzzyship.config import load_model


def scenarios(model, n, nt, horizon, seed=0):
    """Random start speeds and thrust programmes: a constant, then a step at mid-time."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, horizon, nt)
    u0 = rng.uniform(0.0, 14.0, n)
    r_max = float(model.thrust_for_speed(14.5))
    first, second = rng.uniform(0.0, r_max, (2, n))
    thrust = np.where(t[None, :] < horizon / 2, first[:, None], second[:, None])
    return t, u0, thrust


def tight(rhs, t, u0):
    sol = solve_ivp(rhs, (t[0], t[-1]), [u0], method="DOP853", t_eval=t, rtol=1e-12,
                    atol=1e-14)
    return sol.y[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", type=int, default=10_000)
    ap.add_argument("--steps", type=int, default=2_000)
    ap.add_argument("--horizon", type=float, default=1_000.0, help="[s]")
    ap.add_argument("--baseline-scenarios", type=int, default=500)
    ap.add_argument("--control-scenarios", type=int, default=20)
    ap.add_argument("--accuracy-scenarios", type=int, default=20)
    ap.add_argument("--loose-rtol", type=float, default=1e-6)
    args = ap.parse_args()

    model = load_model(CONTAINER)
    m, curve = model.total_mass, model.curve
    t, u0, thrust = scenarios(model, args.scenarios, args.steps, args.horizon)
    print(f"machine: {machine()}")
    print(f"model: {model.name}, {len(model.rules)} rules; {args.scenarios} scenarios x "
          f"{args.steps} steps over {args.horizon:g} s")

    # fuzzyship: nominal, lower and upper for every scenario in one call, at the
    # default tolerance and at a looser one whose error is still below the baseline's
    runs = {}
    for rtol in (1e-9, args.loose_rtol):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = {}
            elapsed = timed(lambda rtol=rtol, result=result: result.update(
                r=model.simulate(thrust, t, u0, rtol=rtol)))
        runs[rtol] = (elapsed, result["r"])

    # baseline: solve_ivp loop on the non-linear model, nominal only
    nb = min(args.baseline_scenarios, args.scenarios)

    def baseline():
        out = []
        for i in range(nb):
            def rhs(tt, y, i=i):
                return (np.interp(tt, t, thrust[i]) - curve(y)) / m

            out.append(solve_ivp(rhs, (t[0], t[-1]), [u0[i]], method="RK45", t_eval=t,
                                 rtol=1e-9).y[0])
        return out

    store = {}
    t_base = timed(lambda: store.update(b=baseline()))
    rate_base = nb / t_base

    # python-control on the nlsys adapter
    rate_ct = None
    try:
        import control as ct

        from fuzzyship.control import to_nlsys

        sys_ = to_nlsys(model)
        nc = min(args.control_scenarios, args.scenarios)

        def with_control():
            for i in range(nc):
                ct.input_output_response(sys_, t, thrust[i], X0=[u0[i]],
                                         solve_ivp_kwargs={"rtol": 1e-9})

        rate_ct = nc / timed(with_control)
    except ImportError as exc:  # the optional extra
        print(f"python-control comparison skipped: {exc}")

    # accuracy against tight solves of each method's own model
    na = min(args.accuracy_scenarios, nb)
    err_fs = dict.fromkeys(runs, 0.0)
    err_base = 0.0
    for i in range(na):
        def ts_rhs(tt, y, i=i):
            return (np.interp(tt, t, thrust[i]) - model.resistance(np.clip(y, 0, 17))) / m

        def nl_rhs(tt, y, i=i):
            return (np.interp(tt, t, thrust[i]) - curve(y)) / m

        ref_ts = tight(ts_rhs, t, u0[i])
        for rtol, (_, res) in runs.items():
            err_fs[rtol] = max(err_fs[rtol], float(np.max(np.abs(res.nominal[i] - ref_ts))))
        err_base = max(err_base, float(np.max(np.abs(store["b"][i] - tight(nl_rhs, t, u0[i])))))

    for rtol, (elapsed, res) in runs.items():
        print(f"fuzzyship simulate rtol {rtol:g} (nominal+lower+upper): {elapsed:.2f} s, "
              f"{args.scenarios / elapsed:,.0f} scenarios/s, max integration error "
              f"{err_fs[rtol]:.2e} m/s, widest band {np.max(res.width):.4f} m/s, "
              f"{len(res.exits)} domain exits, ratio vs baseline "
              f"{args.scenarios / elapsed / rate_base:.1f}x")
    rate_fs = args.scenarios / runs[args.loose_rtol][0]
    print(f"baseline solve_ivp RK45 rtol 1e-9 (nominal only, {nb} scenarios): "
          f"{rate_base:,.0f} scenarios/s, max integration error {err_base:.2e} m/s")
    if rate_ct:
        print(f"python-control input_output_response ({nc} scenarios): {rate_ct:,.1f} "
              f"scenarios/s; ratio {rate_fs / rate_ct:.0f}x")


if __name__ == "__main__":
    main()
