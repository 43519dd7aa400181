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
import sys
import warnings
from pathlib import Path

import numpy as np
from scipy import signal

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import test_fit  # noqa: E402  (the test file's synthetic trials)
from fuzzyship.fit import TrialRun, fit_trial  # noqa: E402


def runs_with_noise(kind: str, seed: int):
    """The boat's runs of ``seed`` with speed noise of ``kind`` (the test file's
    ``ar1_runs`` for white, AR(1) and the mixture: the same draws as its tests)."""
    if kind == "white":
        return test_fit.ar1_runs(seed, 0.0, 0.02)
    if kind.startswith("ar"):
        return test_fit.ar1_runs(seed, float(kind[2:]), 0.02)
    if kind.startswith("mix"):
        return test_fit.ar1_runs(seed, float(kind[3:]), 0.01, white=0.02)
    if kind == "butter":
        rng = np.random.default_rng(100 + seed)
        b, a = signal.butter(2, 0.02)
        runs = []
        for r in test_fit.boat_runs(seed=seed):
            e = signal.lfilter(b, a, rng.normal(0.0, 1.0, r.time.size + 500))[500:]
            runs.append(TrialRun(r.time, r.speed + e * (0.02 / e.std()), thrust=r.thrust,
                                 name=r.name))
        return runs
    raise SystemExit(f"unknown kind {kind!r}: white, arRHO, mixRHO or butter")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("kinds", nargs="+")
    ap.add_argument("--seeds", type=int, default=100)
    args = ap.parse_args()
    # the runs' own white noise beneath the kind's (this script's process only)
    test_fit.NOISE = 1e-4
    warnings.simplefilter("ignore")
    truth = test_fit.TRUTH
    for kind in args.kinds:
        fits = []
        for seed in range(args.seeds):
            runs = runs_with_noise(kind, seed)
            clean = test_fit.boat_runs(seed=seed)
            added = np.concatenate([r.speed - c.speed for r, c in zip(runs, clean, strict=True)])
            fits.append(fit_trial(runs, u0="fit", noise=float(np.std(added))))
        misses, spread = test_fit.coverage_and_calibration(fits)
        n = sum(r.time.size for r in fits[0].runs)
        k_med = float(np.median([n / f.effective_samples for f in fits]))
        print(f"{kind:>8s} ({args.seeds} seeds): coverage "
              + " / ".join(f"{100.0 * (1 - misses[k] / len(fits)):.0f}" for k in truth)
              + " %; spread/error " + " / ".join(f"{spread[k]:.2f}" for k in truth)
              + f"; median k {k_med:.3g}; not a success {sum(not f.success for f in fits)}")


if __name__ == "__main__":
    main()
