"""Coverage of a trial fit's 95 % intervals under correlated speed noise.

Not a timing: the measurement behind docs/fit.md's "Correlated noise" table. Each
seed fits the boat's four thrust runs of ``tests/test_fit.py`` (``boat_runs``: an
exponent-2.4 hull, 1100 kg, 744 samples at 0.2 s) with speed noise of one kind, its
standard deviation given as ``noise=``, and counts how often each interval holds the
true coefficient, exponent and mass; it also prints each parameter's spread over the
seeds against its median standard error (1 when the errors are right).

Kinds: ``white`` (0.02 m/s), ``arRHO`` (AR(1) of 0.02 m/s, lag-1 correlation RHO per
sample, e.g. ``ar0.97``), ``mixRHO`` (0.02 m/s white plus 0.01 m/s of AR(1) at RHO),
``butter`` (white noise through a second-order Butterworth low-pass at 0.02 of the
sampling rate, scaled to 0.02 m/s).

    python benchmarks/fit_coverage.py white ar0.97 ar0.99 butter mix0.97 --seeds 100
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path

import numpy as np
from scipy import signal

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import test_fit  # noqa: E402  (the test file's synthetic trials)
from fuzzyship.fit import TrialRun, fit_trial  # noqa: E402

TRUTH = {"coefficient": test_fit.BOAT.coefficient, "exponent": test_fit.BOAT.exponent,
         "mass": test_fit.BOAT_MASS}


def noise(kind: str, n: int, rng) -> np.ndarray:
    """``n`` samples of speed noise [m/s] of ``kind``."""
    def ar1(rho, sd):
        e = np.empty(n)
        e[0] = rng.normal(0.0, sd)
        kick = rng.normal(0.0, sd * math.sqrt(1.0 - rho**2), n)
        for i in range(1, n):
            e[i] = rho * e[i - 1] + kick[i]
        return e

    if kind == "white":
        return rng.normal(0.0, 0.02, n)
    if kind.startswith("ar"):
        return ar1(float(kind[2:]), 0.02)
    if kind.startswith("mix"):
        return rng.normal(0.0, 0.02, n) + ar1(float(kind[3:]), 0.01)
    if kind == "butter":
        b, a = signal.butter(2, 0.02)
        e = signal.lfilter(b, a, rng.normal(0.0, 1.0, n + 500))[500:]
        return e * (0.02 / e.std())
    raise SystemExit(f"unknown kind {kind!r}: white, arRHO, mixRHO or butter")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("kinds", nargs="+")
    ap.add_argument("--seeds", type=int, default=100)
    args = ap.parse_args()
    test_fit.NOISE = 1e-4  # the runs' own white noise, beneath the kind's
    warnings.simplefilter("ignore")
    for kind in args.kinds:
        fits = []
        for seed in range(args.seeds):
            rng = np.random.default_rng(100 + seed)
            runs, added = [], []
            for r in test_fit.boat_runs(seed=seed):
                e = noise(kind, r.time.size, rng)
                added.append(e)
                runs.append(TrialRun(r.time, r.speed + e, thrust=r.thrust, name=r.name))
            fits.append(fit_trial(runs, u0="fit", noise=float(np.std(np.concatenate(added)))))
        cover = {k: 100.0 * np.mean([f.confidence_intervals[k][0] <= v
                                     <= f.confidence_intervals[k][1] for f in fits])
                 for k, v in TRUTH.items()}
        spread = {k: np.std([f.parameters[k] for f in fits])
                  / np.median([f.standard_errors[k] for f in fits]) for k in TRUTH}
        n = sum(r.time.size for r in fits[0].runs)
        k_med = float(np.median([n / f.effective_samples for f in fits]))
        print(f"{kind:>8s} ({args.seeds} seeds): coverage "
              + " / ".join(f"{cover[k]:.0f}" for k in TRUTH) + " %; spread/error "
              + " / ".join(f"{spread[k]:.2f}" for k in TRUTH)
              + f"; median k {k_med:.3g}; not a success {sum(not f.success for f in fits)}")


if __name__ == "__main__":
    main()
