"""Fill numba's cache before the test workers start: ``python tests/warm_engine.py PART``.

``tests/conftest.py`` runs the two parts side by side in the pytest-xdist controller.
Without them, on a cold cache (a fresh clone), every worker and every subprocess a test
starts (the CLI's, the notebooks' kernels) compiled the same kernels for itself. The
engine's kernels take about 107 s of compiling on the 2-core machine (2026-12-24), two
thirds of it in two specialisations of the whole trajectory: one without a user law and
one for a ``numba.njit`` law's callback. Each part compiles about half, so the two run
side by side:

* ``plain``: the engine without a user law (constant, programmed and fed-back thrust,
  shaft speed) on the serial and the parallel batch kernel, the serial lockstep kernels
  of a Python callable, and ``model.step_shaft_speed``;
* ``callable``: the engine with a ``numba.njit`` law, serial and parallel, the parallel
  lockstep kernels, and ``model.step`` on one, a few and many speeds.

On a warm cache each part only loads what it needs, in 2-3 s.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np

import fuzzyship as fs
from fuzzyship import engine
from fuzzyship.controllers import SpeedFeedback

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
T = np.linspace(0.0, 100.0, 11)
FEW = np.array([5.0, 6.0])
MANY = np.linspace(1.0, 8.0, engine.PARALLEL_BATCH_MIN)  # the parallel batch kernel
LOTS = np.linspace(1.0, 8.0, engine.PARALLEL_STEP_MIN)  # the parallel step kernels


def plain(ship):
    for u0 in (FEW, MANY):
        ship.simulate(1e6, T, u0)
        ship.simulate(fs.Programme([0.0, 50.0, 50.0], [1e6, 1e6, 2e5]), T, u0)
        ship.simulate(SpeedFeedback(ship, 8.0, 2e5, thrust_limits=(0.0, 1.5e6)), T, u0)
        ship.simulate(t=T, u0=u0, shaft_speed=2.0)
    ship.simulate(lambda t, u: np.clip(2e6 * (10.0 - u), 0.0, 1.5e6), T, FEW)
    ship.step_shaft_speed(5.0, 2.0, 1.0)


def callable_law(ship):
    import numba

    @numba.njit
    def law(t, u):
        return min(max(2e6 * (10.0 - u), 0.0), 1.5e6)

    for u0 in (FEW, MANY):
        ship.simulate(law, T, u0)
    ship.simulate(lambda t, u: np.clip(2e6 * (10.0 - u), 0.0, 1.5e6), T, LOTS)
    ship.step(5.0, 1e6, 1.0)
    ship.step(FEW, 1e6, 1.0)
    ship.step(LOTS, 1e6, 1.0)


PARTS = {"plain": plain, "callable": callable_law}

if __name__ == "__main__":
    warnings.simplefilter("ignore")
    PARTS[sys.argv[1]](fs.load_model(CONFIGS / "container_ship.yaml"))
