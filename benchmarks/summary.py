"""Summary outputs: a million scenarios, final value, minimum and maximum only.

The run: the container ship, 10^6 scenarios over 1,000 s, each from a random speed in
[0, 14] m/s under a random constant thrust in [0, R(14.5 m/s)].
``simulate(model, thrust, t, u0, outputs="summary")`` returns, for nominal, lower and
upper, the final value, minimum and maximum of every scenario (``t`` has
``--steps`` output times; none of them is stored). It runs after an untimed warm-up
call on a tiny problem.

Baseline, in the same process: one stacked ``scipy.integrate.solve_ivp`` system over
all scenarios (RK45, rtol 1e-9, vectorised right-hand side on the exact resistance
``model.curve``) with ``t_eval`` at the end only: nominal final speeds. (Under a
constant thrust the speed is monotone, so its minimum and maximum are the start and
the end: the baseline gets them for free.) With ``--baseline-scenarios`` smaller than
``--scenarios`` the baseline runs on that many and its time is scaled linearly (the
output says so). Times are the best of ``--repeat`` runs; the baseline runs first.
Accuracy of the final values is measured against DOP853 at rtol 1e-12 of each
method's own model. Peak RSS (``resource.getrusage``) is printed after each stage, and
reset (Linux ``/proc/self/clear_refs``) before fuzzyship's run, to show that its
memory grows with the scenarios, not with scenarios x outputs.

Target: fuzzyship at least as fast as the baseline (ratio >= 1x) and under 15 s.

    python benchmarks/summary.py
    python benchmarks/summary.py --quick
"""

from __future__ import annotations

import numpy as np
from _common import (
    CONTAINER,
    machine,
    max_error,
    max_thrust,
    parser,
    peak_rss_mb,
    reset_peak_rss,
    run_fuzzyship,
    start_speeds,
    tight,
    timed,
)
from scipy.integrate import solve_ivp

from fuzzyship.config import load_model


def main():
    ap = parser(__doc__)
    ap.add_argument("--scenarios", type=int, default=1_000_000, help="scenarios n")
    ap.add_argument("--baseline-scenarios", type=int, default=None,
                    help="scenarios the baseline runs, time scaled to n (None: all n)")
    ap.add_argument("--horizon", type=float, default=1_000.0, help="simulated time [s]")
    ap.add_argument("--steps", type=int, default=2,
                    help="output times of t (summary over them and the step ends; none "
                         "stored); 2, like the baseline's t_eval at the end only")
    ap.add_argument("--rtol", type=float, default=None,
                    help="fuzzyship's rtol (None: its default 1e-9)")
    ap.add_argument("--accuracy-scenarios", type=int, default=20,
                    help="scenarios checked against the tight DOP853 references")
    ap.add_argument("--atol", type=float, default=1e-6,
                    help="solve_ivp atol of the baseline(s) [m/s]; scipy's own default")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many timed runs")
    args = ap.parse_args()
    if args.quick:
        args.scenarios, args.accuracy_scenarios = 20_000, 5

    model = load_model(CONTAINER)
    m, curve = model.total_mass, model.curve
    lo, hi = model.speed_range
    n = args.scenarios
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, args.horizon, args.steps)
    u0 = start_speeds(rng, n)
    thrust = rng.uniform(0.0, max_thrust(model), n)
    print(f"machine: {machine()}")
    print(f"model: {model.name}, {len(model.rules)} rules; {n:,} scenarios over "
          f"{args.horizon:g} s ({args.steps} output times), constant thrust per scenario")
    print(f"peak RSS after setup (inputs {2 * n * 8 / 1e6:,.1f} MB): {peak_rss_mb():,.0f} MB")

    # baseline: every scenario in one solve_ivp system, final value only (first, so that
    # no thread the compiled engine leaves spinning can slow it down)
    nb = n if args.baseline_scenarios is None else min(args.baseline_scenarios, n)

    def rhs(tt, y):
        return (thrust[:nb] - curve(y)) / m

    box = {}
    t_base = timed(lambda: box.__setitem__("sol", solve_ivp(
        rhs, (t[0], t[-1]), u0[:nb], t_eval=[t[-1]], rtol=1e-9, atol=args.atol)),
        args.repeat)
    sol = box.pop("sol")
    final_base = sol.y[:, -1]
    scaled = "" if nb == n else f" (run on {nb:,}, time scaled linearly to {n:,})"
    t_base *= n / nb
    print(f"peak RSS after baseline: {peak_rss_mb():,.0f} MB")

    # fuzzyship, with the peak RSS reset to the current RSS first
    reset = reset_peak_rss()
    before = peak_rss_mb()
    fs = run_fuzzyship(
        "simulate(model, (n,) thrust, t, u0, outputs='summary')",
        lambda: model.simulate(thrust, t, u0, outputs="summary", rtol=args.rtol), args.repeat,
        warmup=lambda: model.simulate(thrust[:2], t, u0[:2], outputs="summary"))
    if fs is not None:
        peak = peak_rss_mb()
        since = "since a reset before its run" if reset else "over the whole process"
        per = (peak - before) * 2**20 / n
        print(f"peak RSS during fuzzyship ({since}): {peak:,.0f} MB, {per:,.0f} bytes/"
              f"scenario above the {before:,.0f} MB before it (outputs='all' would hold "
              f"{4 * n * args.steps * 8 / 1e6:,.0f} MB of speeds and margins)")

    na = min(args.accuracy_scenarios, nb)
    t_end = t[[0, -1]]

    def exact_rhs(tt, y, k, i):
        return (thrust[i] - curve(y)) / m

    err_base = max_error(final_base[:na], tight(exact_rhs, t_end, u0[:na])[:, -1])
    print(f"baseline stacked solve_ivp RK45 rtol 1e-9 atol {args.atol:g}, t_eval at the end, "
          f"nominal final only{scaled}: {t_base:.2f} s = {t_base / n * 1e6:.2f} us/scenario, "
          f"{sol.nfev} right-hand sides, max final error {err_base:.1e} m/s")

    if fs is None:
        return
    t_fs, res = fs

    def ts_rhs(tt, y, k, i):
        return (thrust[i] - model.resistance(np.clip(y, lo, hi))) / m

    err_fs = max_error(res.final.nominal[:na], tight(ts_rhs, t_end, u0[:na])[:, -1])
    width = float(np.max(res.final.upper - res.final.lower))
    # a constant thrust makes every speed monotone: its extremes are the start and the end
    ends = np.stack([u0, res.final.nominal])
    extremes = max(max_error(res.minimum.nominal, ends.min(0)),
                   max_error(res.maximum.nominal, ends.max(0)))
    print(f"fuzzyship simulate outputs='summary' (final, minimum, maximum of nominal, lower, "
          f"upper): {t_fs:.2f} s = {t_fs / n * 1e6:.2f} us/scenario, max final error "
          f"{err_fs:.1e} m/s (vs its TS model), widest final band {width:.4f} m/s, "
          f"{len(res.exits)} domain exits; nominal minimum/maximum differ from min/max(u0, "
          f"final) by at most {extremes:.1e} m/s")
    ratio = t_base / t_fs
    verdict = "met" if ratio >= 1 and t_fs < 15 else "NOT met"
    print(f"ratio: fuzzyship is {ratio:.2f}x as fast as the baseline; target >= 1x and under "
          f"15 s: {verdict}")


if __name__ == "__main__":
    main()
