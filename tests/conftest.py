"""Fixtures shared by the test modules: two ships most tests can start from."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import fuzzyship as fs
from fuzzyship.config import load_model


def pytest_configure(config):
    """Under pytest-xdist, each worker runs numba on one thread.

    Numba's parallel loops would start a thread per core in each worker, and idle ones
    spin while they wait (docs/engine.md): 44 s against 51 s for four of the engine's
    test files on the 2-core machine. The controller sets it before it starts the
    workers, which inherit it, as do the notebooks' and CLI's subprocesses (numba reads
    it once, at import, and a worker has imported numba before any hook of its own).
    The parallel kernels still run, on one thread; ``tests/test_engine.py::
    test_the_parallel_kernels_on_two_threads`` runs their tests again on two."""
    workers = getattr(config.option, "numprocesses", None)
    if (workers and not hasattr(config, "workerinput")
            and "NUMBA_NUM_THREADS" not in os.environ):
        os.environ["NUMBA_NUM_THREADS"] = "1"
    if (workers and not hasattr(config, "workerinput") and not config.option.collectonly
            and not config.option.help):
        _warm_numba_cache()


# [s] for the warm-up: a cold cache takes about a minute on the 2-core machine
WARM_UP_TIMEOUT = 600


def _warm_numba_cache():
    """Compile the engine into numba's cache once, in two processes side by side, before
    the workers start (``tests/warm_engine.py``): on a cold cache each worker and each
    subprocess compiled it for itself. A whole suite on a cold cache took 4m36 before,
    4m14 with it, on the 2-core machine (2026-12-24); on a warm cache it costs 2-3 s. A
    failure is reported and left to the tests; a hung part is stopped."""
    import subprocess
    import sys

    script = Path(__file__).resolve().parent / "warm_engine.py"
    runs = {part: subprocess.Popen([sys.executable, str(script), part],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                   text=True)
            for part in ("plain", "callable")}
    for part, run in runs.items():
        try:
            _, err = run.communicate(timeout=WARM_UP_TIMEOUT)
        except subprocess.TimeoutExpired:
            run.kill()
            run.communicate()
            print(f"tests/warm_engine.py {part}: stopped after {WARM_UP_TIMEOUT} s; the "
                  "tests compile what they need themselves", file=sys.stderr)
            continue
        if run.returncode != 0:
            tail = err.strip().splitlines()[-1] if err.strip() else ""
            print(f"tests/warm_engine.py {part} failed (exit {run.returncode}): {tail}; the "
                  "tests compile what they need themselves", file=sys.stderr)


CONFIGS = Path(__file__).resolve().parents[1] / "configs"


@pytest.fixture(scope="session")
def ship():
    """The Son & Nomoto container ship of ``configs/container_ship.yaml``, with its
    propeller; its speed range has no astern part."""
    return load_model(CONFIGS / "container_ship.yaml")


@pytest.fixture(scope="session")
def boat():
    """A small boat with an astern range, so that a current of either sign is allowed:
    R = 20 u|u| N, 1100 kg, three trapezoid regimes on [-3, 10] m/s."""
    return fs.SurgeModel(
        mass=1000.0, added_mass=100.0, curve=fs.PowerLaw(20.0, 2.0), speed_range=(-3.0, 10.0),
        tolerance=0.2,
        regimes=[fs.Regime("astern", fs.Membership("trapmf", (-3, -3, -1, 0.5))),
                 fs.Regime("slow", fs.Membership("trapmf", (-1, 0.5, 3, 5))),
                 fs.Regime("fast", fs.Membership("trapmf", (3, 5, 10, 10)))])
