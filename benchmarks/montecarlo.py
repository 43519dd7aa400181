"""Monte Carlo at scale: scenarios per second in one process and on a 2-worker cluster.

The run: the container ship, 10^6 scenarios over 1,000 s (``t = [0, 1000]``), each from
a random speed in [0, 14] m/s under a random constant thrust in [0, R(14.5 m/s)], as
in ``summary.py``. ``fuzzyship.monte_carlo(model, t, u0=..., thrust=...,
outputs="summary")`` returns, per scenario, the final value, minimum and maximum of the
nominal speed and of both bounds.

Measured, in this order, each after an untimed warm-up on a tiny problem:

1. (``--simulate``) one ``simulate`` call over all scenarios, the reference the others
   must equal bit for bit;
2. ``monte_carlo`` in this process: chunks of ``--chunk-size`` one after another, each
   on every core through the engine's parallel loop;
3. ``monte_carlo`` on a ``dask.distributed.LocalCluster(n_workers=--workers,
   processes=True, threads_per_worker=1)``; the cluster's start-up is timed apart,
   and every worker loads the compiled engine before the timed run. Each worker's
   engine runs ``--numba-threads`` threads (``NUMBA_NUM_THREADS``, set through dask's
   ``distributed.nanny.pre-spawn-environ``), so that workers x threads need not exceed
   the cores.

Every path's per-scenario numbers are compared with the first path's, bit for bit.
Times are the best of ``--repeat`` runs.

    python benchmarks/montecarlo.py
    python benchmarks/montecarlo.py --quick
"""

from __future__ import annotations

import time

import numpy as np
from _common import CONTAINER, machine, max_thrust, parser, quiet, start_speeds, timed

from fuzzyship import monte_carlo
from fuzzyship.config import load_model


def _warm():
    """On a worker: load the engine's compiled kernels; its thread count."""
    import numba

    import fuzzyship as fs

    model = fs.load_model(CONTAINER)
    model.simulate(np.array([1e5, 2e5]), np.array([0.0, 10.0]), np.array([1.0, 2.0]),
                   outputs="summary")
    return numba.config.NUMBA_NUM_THREADS


def _same(a, b) -> bool:
    """Every per-scenario number equal, bit for bit."""
    pairs = list(zip(a.final + a.minimum + a.maximum, b.final + b.minimum + b.maximum,
                     strict=True))
    pairs += [(a.numerical_margin, b.numerical_margin), (a.steps, b.steps),
              (a.exit_time, b.exit_time)]
    return all(np.array_equal(x, y) for x, y in pairs)


def main():
    ap = parser(__doc__)
    ap.add_argument("--scenarios", type=int, default=1_000_000, help="scenarios n")
    ap.add_argument("--horizon", type=float, default=1_000.0, help="simulated time [s]")
    ap.add_argument("--chunk-size", type=int, default=100_000, help="scenarios per chunk")
    ap.add_argument("--workers", type=int, default=2, help="worker processes of the cluster")
    ap.add_argument("--numba-threads", type=int, default=1,
                    help="engine threads per worker (NUMBA_NUM_THREADS of its process)")
    ap.add_argument("--simulate", action="store_true",
                    help="also time one simulate call over all scenarios")
    ap.add_argument("--repeat", type=int, default=1, help="best of this many timed runs")
    args = ap.parse_args()
    if args.quick:
        args.scenarios, args.chunk_size = 20_000, 5_000

    model = load_model(CONTAINER)
    n = args.scenarios
    rng = np.random.default_rng(0)
    t = np.array([0.0, args.horizon])
    u0 = start_speeds(rng, n)
    thrust = rng.uniform(0.0, max_thrust(model), n)
    print(f"machine: {machine()}")
    print(f"model: {model.name}, {len(model.rules)} rules; {n:,} scenarios over "
          f"{args.horizon:g} s, t = [0, {args.horizon:g}], outputs='summary', constant "
          f"thrust per scenario, chunks of {args.chunk_size:,}")

    def run(**kw):
        return monte_carlo(model, t, u0=u0, thrust=thrust, chunk_size=args.chunk_size, **kw)

    with quiet():
        monte_carlo(model, t, u0=u0[:4], thrust=thrust[:4], chunk_size=2)  # warm-up
    results = {}
    if args.simulate:
        box = {}
        with quiet():
            seconds = timed(lambda: box.__setitem__(
                "r", model.simulate(thrust, t, u0, outputs="summary")), args.repeat)
        results["simulate"] = (seconds, box["r"])
        print(f"one simulate call: {seconds:.2f} s = {n / seconds:,.0f} scenarios/s")

    box = {}
    with quiet():
        seconds = timed(lambda: box.__setitem__("r", run()), args.repeat)
    local = box["r"]
    print(f"monte_carlo in this process: {seconds:.2f} s = {n / seconds:,.0f} scenarios/s "
          f"({len(local.exits)} domain exits)")
    if "simulate" in results:
        first = results["simulate"][1]
        same = all(np.array_equal(x, y) for x, y in zip(
            local.final + local.minimum + local.maximum,
            first.final + first.minimum + first.maximum, strict=True))
        print(f"  equal to the simulate call, bit for bit: {same}")
    results["local"] = (seconds, local)

    try:
        import dask
        from distributed import Client, LocalCluster
    except ImportError:
        print('distributed is not installed: pip install "fuzzyship[scale]"')
        return
    tic = time.perf_counter()
    environ = {"distributed.nanny.pre-spawn-environ.NUMBA_NUM_THREADS": str(args.numba_threads)}
    with dask.config.set(environ), \
            LocalCluster(n_workers=args.workers, processes=True, threads_per_worker=1,
                         dashboard_address=None) as cluster, Client(cluster) as client:
        start = time.perf_counter() - tic
        tic = time.perf_counter()
        threads = client.run(_warm)
        warm = time.perf_counter() - tic
        box = {}
        with quiet():
            seconds = timed(lambda: box.__setitem__("r", run(client=client)), args.repeat)
        remote = box["r"]
    print(f"monte_carlo on a LocalCluster of {args.workers} worker processes "
          f"(threads_per_worker=1, engine threads {sorted(threads.values())}): "
          f"{seconds:.2f} s = {n / seconds:,.0f} scenarios/s; cluster start {start:.1f} s "
          f"and worker warm-up {warm:.1f} s not included")
    print(f"  equal to the in-process run, bit for bit: {_same(remote, local)}")
    base = results["local"][0]
    print(f"ratio: the cluster runs at {base / seconds:.2f}x the in-process throughput")


if __name__ == "__main__":
    main()
