"""Shared helpers for the benchmark scripts (not part of the package)."""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import resource
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CONTAINER = ROOT / "configs" / "container_ship.yaml"

#: What a benchmark prints when a fuzzyship call of the coming API fails.
NEW_API_MISSING = "fuzzyship: new API not available yet ({})"

#: Start speeds of the random scenarios [m/s].
U0_RANGE = (0.0, 14.0)


def machine() -> str:
    """One line naming the machine, for the README's figures."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numpy
    import scipy

    line = (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"numpy {numpy.__version__}, scipy {scipy.__version__}")
    try:
        import numba

        line += f", numba {numba.__version__} ({numba.config.NUMBA_NUM_THREADS} threads)"
    except ImportError:
        pass
    try:
        line += f"; load average {os.getloadavg()[0]:.2f} at start"
    except OSError:
        pass
    return line


def timed(fn, repeat: int = 1) -> float:
    """Best wall time of ``repeat`` calls [s]."""
    best = float("inf")
    for _ in range(repeat):
        tic = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - tic)
    return best


def median_call(fn, number: int = 2000, repeat: int = 15) -> float:
    """Median time of one call [s] over ``repeat`` batches of ``number`` calls."""
    import timeit

    return statistics.median(timeit.repeat(fn, number=number, repeat=repeat)) / number


# -- command line ---------------------------------------------------------------------


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Defaults shown in --help, and the module docstring kept as written."""


def parser(doc: str, quick_help: str = "small smoke run (overrides the sizes; its figures "
                                         "mean nothing)") -> argparse.ArgumentParser:
    """An argument parser whose --help shows the module docstring and every default."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=_Formatter)
    ap.add_argument("--quick", action="store_true", help=quick_help)
    return ap


# -- calling the coming fuzzyship API -------------------------------------------------


def fuzzyship_errors() -> tuple[type[BaseException], ...]:
    """What a call of the new API raises while the engine does not provide it yet."""
    from fuzzyship.errors import ParameterError

    return (TypeError, AttributeError, ParameterError)


@contextlib.contextmanager
def quiet():
    """Silence warnings (domain exits are counted from ``result.exits`` instead)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def run_fuzzyship(label: str, fn, repeat: int = 1, warmup=None):
    """Time ``fn()``, a call of fuzzyship's new API: ``(best seconds, result)``.

    ``warmup`` (untimed, e.g. a tiny problem of the same kind) runs first, so that a
    compiled engine is measured after its first-use compilation (``compile.py``
    measures that). Returns None, after printing :data:`NEW_API_MISSING`, when the
    call raises TypeError, AttributeError or ParameterError: the API is not there yet.
    Only the fuzzyship call is inside the ``try``.
    """
    box = {}
    try:
        with quiet():
            if warmup is not None:
                warmup()
            seconds = timed(lambda: box.__setitem__("r", fn()), repeat)
    except fuzzyship_errors() as exc:
        print(NEW_API_MISSING.format(f"{label}: {type(exc).__name__}: {exc}"))
        return None
    return seconds, box["r"]


# -- scenarios and baselines -------------------------------------------------------------


def start_speeds(rng, n: int) -> np.ndarray:
    """Random start speeds [m/s], uniform on :data:`U0_RANGE`."""
    return rng.uniform(*U0_RANGE, n)


def max_thrust(model) -> float:
    """The top of the random constant thrusts [N]: ``R(14.5 m/s)`` of the TS model."""
    return float(model.thrust_for_speed(14.5))


def solve_pieces(rhs, t, y0, breaks=(), *, method="RK45", rtol=1e-9, atol=1e-6):
    """``solve_ivp`` of ``y' = rhs(tt, y, piece)`` at the outputs ``t``, restarted at breaks.

    ``y0`` is a vector: one call integrates all its components as one stacked system
    (solve_ivp controls the RMS of the error over them). ``piece`` is the index of the
    interval between ``breaks`` that the call covers, so a step in the forcing at a
    break is exact. ``atol`` defaults to scipy's own default. Returns ``y`` at ``t``,
    shape ``(len(y0), len(t))``.
    """
    from scipy.integrate import solve_ivp

    t = np.asarray(t, dtype=float)
    y = np.atleast_1d(np.asarray(y0, dtype=float))
    edges = [t[0], *sorted(float(b) for b in breaks if t[0] < b < t[-1]), t[-1]]
    out = np.empty((len(y), len(t)))
    for k in range(len(edges) - 1):
        a, b = edges[k], edges[k + 1]
        last = k == len(edges) - 2
        sel = (t >= a) & ((t <= b) if last else (t < b))
        t_eval = t[sel] if last else np.append(t[sel], b)  # the end state starts the next
        sol = solve_ivp(lambda tt, yy, k=k: rhs(tt, yy, k), (a, b), y, method=method,
                        t_eval=t_eval, rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed on [{a}, {b}] s: {sol.message}")
        out[:, sel] = sol.y if last else sol.y[:, :-1]
        y = sol.y[:, -1]
    return out


def tight(rhs, t, y0, breaks=()) -> np.ndarray:
    """Reference speeds: DOP853 at rtol 1e-12, atol 1e-14, one scenario per solve.

    Scenarios are solved one at a time so that each meets the tolerance by itself (a
    stacked solve controls only the RMS over scenarios); ``rhs(tt, y, piece, i)``
    gets the scenario index ``i``. Returns shape ``(len(y0), len(t))``.
    """
    y0 = np.atleast_1d(np.asarray(y0, dtype=float))
    return np.vstack([
        solve_pieces(lambda tt, y, k, i=i: rhs(tt, y, k, i), t, [y0[i]], breaks,
                     method="DOP853", rtol=1e-12, atol=1e-14)
        for i in range(len(y0))
    ])


def corners(t, samples) -> np.ndarray:
    """Times where the piecewise-linear programme through ``samples`` at ``t`` bends."""
    bend = np.nonzero(np.diff(np.asarray(samples, dtype=float), 2))[0] + 1
    return np.asarray(t, dtype=float)[bend]


def max_error(a, b) -> float:
    """Largest absolute difference [m/s]."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far [MB] (``resource.getrusage``)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 2**20 if sys.platform == "darwin" else peak / 2**10  # bytes vs KiB


def reset_peak_rss() -> bool:
    """Reset the peak RSS to the current RSS (Linux ``/proc/self/clear_refs``); False if not."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
    except OSError:
        return False
    return True
