"""Batch throughput: many scenarios x many output times, nominal plus guaranteed bounds.

The run: the container ship, 10,000 scenarios x 2,000 output times over 1,000 s. Each
scenario starts at a random speed in [0, 14] m/s under a random constant thrust in
[0, R(14.5 m/s)] that steps to another such constant at mid-time. fuzzyship computes
nominal, lower and upper with ``simulate(model, thrust, t, u0, outputs="all")``; its
thrust is the ``(n, len(t))`` sample array, joined linearly, so its step is a ramp over
one output interval. Baselines, in the same process, nominal only, on the exact
non-linear resistance ``model.curve``:

(a) stacked (the one that counts): one ``scipy.integrate.solve_ivp`` system holding
    all scenarios, RK45 at rtol 1e-9, a vectorised right-hand side, restarted at the
    step time (two calls, t_eval at the outputs). It gets the exact step.
(b) loop: the same per scenario in a Python loop, on a subset, scaled linearly.
(c) writes: numpy allocating and filling arrays of the size of fuzzyship's outputs
    (3 x n x nt speeds plus an n x nt margin, float64), best of 3; no engine that
    materialises every output can beat it.

Accuracy is measured, not assumed: each method's largest error against DOP853 at
rtol 1e-12 (restarted at the programme's corners) of the model it integrates, on the
first ``--accuracy-scenarios`` scenarios: the TS model (``model.resistance``, speeds
clipped into the range) for fuzzyship's nominal, the exact curve for the baselines.

Times are the best of ``--repeat`` runs (the loop runs once); fuzzyship runs last,
after an untimed warm-up call on a tiny problem (``compile.py`` measures compilation).

Target: fuzzyship faster than (a) while computing three lines to its one, at no worse
measured accuracy; fuzzyship time / (c) shows how far it is from the memory floor.

    python benchmarks/batch.py
    python benchmarks/batch.py --quick
"""

from __future__ import annotations

import numpy as np
from _common import (
    CONTAINER,
    corners,
    machine,
    max_error,
    max_thrust,
    parser,
    run_fuzzyship,
    solve_pieces,
    start_speeds,
    tight,
    timed,
)

from fuzzyship.config import load_model


def scenarios(model, n, nt, horizon, seed=0):
    """Random start speeds and thrust programmes: a constant, then a step at mid-time.

    Returns ``t``, ``u0``, the two constants ``first`` and ``second`` of shape ``(n,)``
    [N], the step time [s], and the ``(n, nt)`` samples over ``t`` (``first`` at
    outputs before the step time, ``second`` from it on).
    """
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, horizon, nt)
    u0 = start_speeds(rng, n)
    first, second = rng.uniform(0.0, max_thrust(model), (2, n))
    t_step = horizon / 2
    samples = np.where(t[None, :] < t_step, first[:, None], second[:, None])
    return t, u0, first, second, t_step, samples


def main():
    ap = parser(__doc__)
    ap.add_argument("--scenarios", type=int, default=10_000, help="scenarios n")
    ap.add_argument("--steps", type=int, default=2_000, help="output times nt")
    ap.add_argument("--horizon", type=float, default=1_000.0, help="simulated time [s]")
    ap.add_argument("--loop-scenarios", type=int, default=500,
                    help="scenarios the per-scenario loop (b) runs; scaled to n")
    ap.add_argument("--accuracy-scenarios", type=int, default=20,
                    help="scenarios checked against the tight DOP853 references")
    ap.add_argument("--rtol", type=float, default=None,
                    help="fuzzyship's rtol (None: the engine's default)")
    ap.add_argument("--atol", type=float, default=1e-6,
                    help="solve_ivp atol of the baseline(s) [m/s]; scipy's own default")
    ap.add_argument("--repeat", type=int, default=3,
                    help="best of this many runs of (a) and of fuzzyship (the loop runs once)")
    ap.add_argument("--write-repeat", type=int, default=3, help="best of this many writes (c)")
    ap.add_argument("--control-scenarios", type=int, default=20,
                    help="python-control input_output_response runs on to_nlsys (0: skip)")
    args = ap.parse_args()
    if args.quick:
        args.scenarios, args.steps, args.loop_scenarios = 200, 200, 20
        args.accuracy_scenarios, args.control_scenarios = 5, 2

    model = load_model(CONTAINER)
    m, curve = model.total_mass, model.curve
    lo, hi = model.speed_range
    n, nt = args.scenarios, args.steps
    t, u0, first, second, t_step, samples = scenarios(model, n, nt, args.horizon)
    print(f"machine: {machine()}")
    print(f"model: {model.name}, {len(model.rules)} rules; {n} scenarios x {nt} outputs over "
          f"{args.horizon:g} s, thrust step at {t_step:g} s")

    # (c) the memory floor: allocate and fill what fuzzyship returns
    def write_outputs():
        speeds = np.empty((3, n, nt))
        margin = np.empty((n, nt))
        for k in range(3):
            np.add(u0[:, None], t[None, :], out=speeds[k])
        np.multiply(u0[:, None], t[None, :], out=margin)
        return speeds, margin

    t_write = timed(write_outputs, args.write_repeat)
    write_mb = 4 * n * nt * 8 / 1e6

    # (a) stacked: every scenario in one solve_ivp system, exact step by restart
    thrusts = (first, second)

    def stacked_rhs(tt, y, k):
        return (thrusts[k] - curve(y)) / m

    box = {}
    t_stacked = timed(lambda: box.__setitem__("stacked", solve_pieces(
        stacked_rhs, t, u0, [t_step], rtol=1e-9, atol=args.atol)), args.repeat)
    stacked = box.pop("stacked")

    # (b) loop: one solve_ivp (two, for the step) per scenario, on a subset
    nb = min(args.loop_scenarios, n)
    na = min(args.accuracy_scenarios, nb)

    def loop():
        out = []
        for i in range(nb):
            thr = (first[i], second[i])
            y = solve_pieces(lambda tt, y, k, thr=thr: (thr[k] - curve(y)) / m, t, [u0[i]],
                             [t_step], rtol=1e-9, atol=args.atol)
            if i < na:
                out.append(y[0])
        return out

    t_loop_sub = timed(lambda: box.__setitem__("loop", loop()))
    looped = np.array(box.pop("loop"))
    t_loop = t_loop_sub * n / nb

    # accuracy against tight solves of each method's own model
    def exact_rhs(tt, y, k, i):
        return ((first[i], second[i])[k] - curve(y)) / m

    ref_exact = tight(exact_rhs, t, u0[:na], [t_step])
    err_stacked = max_error(stacked[:na], ref_exact)
    err_loop = max_error(looped, ref_exact)
    print(f"(a) stacked solve_ivp RK45 rtol 1e-9 atol {args.atol:g}, one system of {n}, exact "
          f"step, nominal only, best of {args.repeat}: {t_stacked:.2f} s = "
          f"{t_stacked / n * 1e3:.3f} ms/scenario, max integration error {err_stacked:.1e} m/s")
    print(f"(b) loop of solve_ivp RK45 rtol 1e-9 atol {args.atol:g} per scenario ({nb} run, "
          f"scaled to {n}): {t_loop:.2f} s = {t_loop / n * 1e3:.3f} ms/scenario, max "
          f"integration error {err_loop:.1e} m/s")
    print(f"(c) numpy allocate+fill 4 x {n} x {nt} float64 ({write_mb:,.0f} MB), best of "
          f"{args.write_repeat}: {t_write:.3f} s")

    # fuzzyship: nominal, lower and upper of every scenario in one call, warmed up first
    kwargs = {"outputs": "all"} if args.rtol is None else {"outputs": "all", "rtol": args.rtol}
    fs = run_fuzzyship(
        "simulate(model, (n, nt) samples, t, u0, outputs='all')",
        lambda: model.simulate(samples, t, u0, **kwargs), args.repeat,
        warmup=lambda: model.simulate(samples[:2, :20], t[:20], u0[:2], **kwargs))

    if fs is not None:
        t_fs, res = fs
        bends = np.unique(np.concatenate([corners(t, samples[i]) for i in range(na)]))

        def ts_rhs(tt, y, k, i):
            return (np.interp(tt, t, samples[i]) - model.resistance(np.clip(y, lo, hi))) / m

        err_fs = max_error(res.nominal[:na], tight(ts_rhs, t, u0[:na], bends))
        width = float(np.max(res.upper - res.lower))
        print(f"fuzzyship simulate outputs='all' (nominal+lower+upper), rtol "
              f"{args.rtol or 'default'}: {t_fs:.2f} s = {t_fs / n * 1e3:.3f} ms/scenario, max "
              f"integration error {err_fs:.1e} m/s (vs its TS model), widest band {width:.4f} "
              f"m/s, {len(res.exits)} domain exits")
        print(f"ratio: fuzzyship is {t_stacked / t_fs:.2f}x as fast as (a) stacked, "
              f"{t_loop / t_fs:.1f}x as fast as (b) loop; fuzzyship time / (c) numpy writes "
              f"= {t_fs / t_write:.1f}")
    else:
        t_fs = None

    if args.control_scenarios > 0:
        control_comparison(model, t, u0, samples, args.control_scenarios, t_fs, n)


def control_comparison(model, t, u0, samples, nc, t_fs, n):
    """python-control's ``input_output_response`` on the ``to_nlsys`` adapter."""
    try:
        import control as ct
    except ImportError as exc:  # the optional extra
        print(f"python-control comparison skipped: {exc}")
        return

    from fuzzyship.control import to_nlsys

    nc = min(nc, len(u0))

    def with_control():
        sys_ = to_nlsys(model)
        for i in range(nc):
            ct.input_output_response(sys_, t, samples[i], X0=[u0[i]],
                                     solve_ivp_kwargs={"rtol": 1e-9})

    found = run_fuzzyship("python-control on fuzzyship.control.to_nlsys", with_control)
    if found is None:
        return
    seconds = found[0]
    line = (f"python-control input_output_response on to_nlsys ({nc} scenarios): "
            f"{seconds / nc * 1e3:.1f} ms/scenario")
    if t_fs is not None:
        line += f"; fuzzyship is {seconds / nc * n / t_fs:.0f}x as fast"
    print(line)


if __name__ == "__main__":
    main()
