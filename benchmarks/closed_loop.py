"""Closed loop: state-feedback thrust ``T = f(t, u)``, many scenarios, with bounds.

The run: the container ship, 1,000 scenarios from random speeds in [0, 14] m/s, over
600 s with outputs every second (``t = linspace(0, 600, 601)``), under the saturated
proportional law ``T = clip(2e6 (10 - u), 0, 1.5e6)`` [N]. fuzzyship computes nominal,
lower and upper (``outputs="all"``) with the law given three ways:

(i)   a vectorised Python callable ``lambda t, u: np.clip(2e6*(10-u), 0, 1.5e6)``, called
      once per integration stage for all scenarios;
(ii)  a ``numba.njit`` function ``f(t, u)`` of two floats (compiled into the loop); its
      first call, which compiles it, is reported apart from a second call;
(iii) the built-in ``SpeedFeedback(model, 10.0, 2e6, thrust_limits=(0, 1.5e6))``, which
      adds the feedforward ``R_nom(10)``: ``T = clip(R_nom(10) + 2e6 (10 - u), 0, 1.5e6)``.

Baselines, in the same process, nominal only, on the exact resistance ``model.curve``:
one stacked ``solve_ivp`` system over all scenarios (RK45, rtol 1e-9, vectorised
right-hand side) with the same law, for (iii) with the SpeedFeedback law (feedforward
``model.thrust_for_speed(10.0)``), and a per-scenario ``solve_ivp`` loop on a subset,
scaled. Accuracy is measured against DOP853 at rtol 1e-12 of each method's own model.
Times are the best of ``--repeat`` runs (the loop runs once); fuzzyship runs after the
baselines, (i) and (iii) after an untimed warm-up call on a tiny problem.

Targets: (i) within 3x of the stacked baseline's time (fuzzyship computes three lines
to its one); (ii) and (iii) at least 3x faster than the stacked baseline, at equal or
better measured accuracy. fuzzyship runs at its default rtol, far more accurate than the
baseline; each law is then also timed at the loosest rtol of :data:`MATCH_RTOLS` at which
its nominal error is still at most the baseline's (``--no-matched`` skips that).

    python benchmarks/closed_loop.py
    python benchmarks/closed_loop.py --quick
"""

from __future__ import annotations

import numpy as np
from _common import (
    CONTAINER,
    machine,
    max_error,
    parser,
    quiet,
    run_fuzzyship,
    solve_pieces,
    start_speeds,
    tight,
    timed,
)

from fuzzyship.config import load_model

GAIN, TARGET, T_MAX = 2e6, 10.0, 1.5e6  # [N s/m], [m/s], [N]

#: The rtols tried for the matched-accuracy run, loosest first.
MATCH_RTOLS = (1e-5, 1e-6, 1e-7, 1e-8)


def feedback(t, u):
    """The law as a user writes it for numpy: vectorised over speeds ``u``."""
    return np.clip(GAIN * (TARGET - u), 0.0, T_MAX)


def njit_feedback():
    """The same law as a ``numba.njit`` function of two floats (compiled lazily)."""
    import numba

    @numba.njit
    def law(t, u):
        demand = 2e6 * (10.0 - u)
        return min(max(demand, 0.0), 1.5e6)

    return law


def main():
    ap = parser(__doc__)
    ap.add_argument("--scenarios", type=int, default=1_000, help="scenarios n")
    ap.add_argument("--horizon", type=float, default=600.0, help="simulated time [s]")
    ap.add_argument("--steps", type=int, default=601, help="output times")
    ap.add_argument("--loop-scenarios", type=int, default=100,
                    help="scenarios the per-scenario solve_ivp loop runs; scaled to n")
    ap.add_argument("--accuracy-scenarios", type=int, default=10,
                    help="scenarios checked against the tight DOP853 references")
    ap.add_argument("--atol", type=float, default=1e-6,
                    help="solve_ivp atol of the baseline(s) [m/s]; scipy's own default")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many timed runs")
    ap.add_argument("--no-matched", dest="matched", action="store_false",
                    help="skip the runs at the loosest rtol that matches the baseline's "
                         "accuracy")
    args = ap.parse_args()
    if args.quick:
        args.scenarios, args.loop_scenarios, args.accuracy_scenarios = 50, 10, 3

    model = load_model(CONTAINER)
    m, curve = model.total_mass, model.curve
    lo, hi = model.speed_range
    n = args.scenarios
    t = np.linspace(0.0, args.horizon, args.steps)
    u0 = start_speeds(np.random.default_rng(0), n)
    feedforward = float(model.thrust_for_speed(TARGET))

    def speed_feedback_law(tt, u):
        return np.clip(feedforward + GAIN * (TARGET - u), 0.0, T_MAX)

    print(f"machine: {machine()}")
    print(f"model: {model.name}, {len(model.rules)} rules; {n} scenarios, {args.steps} outputs "
          f"over {args.horizon:g} s; law clip({GAIN:g} ({TARGET:g} - u), 0, {T_MAX:g}) N; "
          f"SpeedFeedback feedforward R_nom({TARGET:g}) = {feedforward:.1f} N")

    def per_scenario_ms(seconds):
        return seconds / n * 1e3

    # baselines: stacked solve_ivp over all scenarios, each law
    def stacked(law, y0=u0):
        return solve_pieces(lambda tt, y, k: (law(tt, y) - curve(y)) / m, t, y0,
                            rtol=1e-9, atol=args.atol)

    box = {}
    t_stacked = timed(lambda: box.__setitem__("p", stacked(feedback)), args.repeat)
    t_stacked_sf = timed(lambda: box.__setitem__("sf", stacked(speed_feedback_law)),
                         args.repeat)
    nb = min(args.loop_scenarios, n)
    t_loop = timed(lambda: [stacked(feedback, [u0[i]]) for i in range(nb)]) * n / nb

    na = min(args.accuracy_scenarios, n)
    ref = {}
    for name, law in (("p", feedback), ("sf", speed_feedback_law)):
        ref[name] = tight(lambda tt, y, k, i, law=law: (law(tt, y) - curve(y)) / m, t, u0[:na])
    err = {name: max_error(box[name][:na], ref[name]) for name in ref}
    print(f"baseline stacked solve_ivp RK45 rtol 1e-9 atol {args.atol:g}, one system of {n}, "
          f"nominal only: {per_scenario_ms(t_stacked):.3f} ms/scenario ({t_stacked:.2f} s), max "
          f"integration error {err['p']:.1e} m/s")
    print(f"baseline stacked, SpeedFeedback law: {per_scenario_ms(t_stacked_sf):.3f} ms/scenario "
          f"({t_stacked_sf:.2f} s), max integration error {err['sf']:.1e} m/s")
    print(f"baseline loop of solve_ivp per scenario ({nb} run, scaled): "
          f"{per_scenario_ms(t_loop):.3f} ms/scenario ({t_loop:.2f} s)")

    def accuracy(res, law):
        def ts_rhs(tt, y, k, i):
            return (law(tt, y) - model.resistance(np.clip(y, lo, hi))) / m

        return max_error(res.nominal[:na], tight(ts_rhs, t, u0[:na]))

    def report(label, seconds, res, base, law):
        print(f"fuzzyship {label}: {per_scenario_ms(seconds):.3f} ms/scenario ({seconds:.2f} s), "
              f"max integration error {accuracy(res, law):.1e} m/s (vs its TS model), widest "
              f"band {float(np.max(res.upper - res.lower)):.4f} m/s, {len(res.exits)} domain "
              f"exits; time / stacked {seconds / base:.2f}, stacked / time "
              f"{base / seconds:.2f}, loop / time {t_loop / seconds:.1f}")

    def simulate(thrust, k=n, **kw):
        return model.simulate(thrust, t, u0[:k], outputs="all", **kw)

    def matched(thrust, base, base_err, law):
        """Time at the loosest rtol whose nominal error is at most the baseline's."""
        if not args.matched:
            return
        for rtol in MATCH_RTOLS:
            runs = {}
            seconds = timed(lambda rtol=rtol, runs=runs: runs.__setitem__(
                "r", simulate(thrust, rtol=rtol)), args.repeat)
            error = accuracy(runs["r"], law)
            if error <= base_err:
                print(f"  at matched accuracy, rtol {rtol:g}: {per_scenario_ms(seconds):.3f} "
                      f"ms/scenario ({seconds:.2f} s), max integration error {error:.1e} m/s "
                      f"(baseline {base_err:.1e}); time / stacked {seconds / base:.2f}, "
                      f"stacked / time {base / seconds:.2f}")
                return
        print(f"  at matched accuracy: no rtol of {MATCH_RTOLS} is as accurate as the "
              f"baseline ({base_err:.1e} m/s)")

    def warm(thrust):
        return lambda: model.simulate(thrust, t[:11], u0[:2], outputs="all")

    # (i) the Python callable
    fs = run_fuzzyship("simulate(thrust=Python f(t, u), outputs='all')",
                       lambda: simulate(feedback), args.repeat, warmup=warm(feedback))
    if fs is not None:
        report("(i) Python feedback", *fs, t_stacked, feedback)
        print(f"  target: time / stacked <= 3: {'met' if fs[0] / t_stacked <= 3 else 'NOT met'}")
        matched(feedback, t_stacked, err["p"], feedback)

    # (ii) numba.njit f(t, u): the first call compiles it
    try:
        law = njit_feedback()
    except ImportError as exc:
        print(f"(ii) skipped: {exc}")
    else:
        first = run_fuzzyship("simulate(thrust=numba.njit f(t, u), outputs='all')",
                              lambda: simulate(law))
        if first is not None:
            t_first = first[0]
            fs = run_fuzzyship("simulate(thrust=numba.njit f(t, u)), second call",
                               lambda: simulate(law), args.repeat)
            if fs is not None:
                print(f"fuzzyship (ii) numba.njit feedback, first call (compiles it): "
                      f"{t_first:.2f} s, {t_first - fs[0]:.2f} s more than a later call (the "
                      f"compile)")
                report("(ii) numba.njit feedback, second call", *fs, t_stacked, feedback)
                verdict = "met" if t_stacked / fs[0] >= 3 else "NOT met"
                print(f"  target: stacked / time >= 3: {verdict}")
                matched(law, t_stacked, err["p"], feedback)

    # (iii) the built-in law
    from fuzzyship.controllers import SpeedFeedback

    with quiet():
        built_in = SpeedFeedback(model, TARGET, GAIN, thrust_limits=(0.0, T_MAX))
    fs = run_fuzzyship("simulate(thrust=SpeedFeedback(...), outputs='all')",
                       lambda: simulate(built_in), args.repeat, warmup=warm(built_in))
    if fs is not None:
        report("(iii) built-in SpeedFeedback", *fs, t_stacked_sf, speed_feedback_law)
        verdict = "met" if t_stacked_sf / fs[0] >= 3 else "NOT met"
        print(f"  target: stacked (SpeedFeedback law) / time >= 3: {verdict}")
        matched(built_in, t_stacked_sf, err["sf"], speed_feedback_law)


if __name__ == "__main__":
    main()
