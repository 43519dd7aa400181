"""Helpers shared by the test modules (import them: ``from helpers import ...``).

The references: the exact non-linear speed by ``scipy.integrate.solve_ivp`` (DOP853),
restarted at every corner or jump of the force, each piece seeing the force one-sided,
so that no step straddles a discontinuity. The command line: run ``fuzzyship.cli.main``
in-process and check a one-line error. The stress run: import ``benchmarks/stress.py``
to rerun one of its batches by seed.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from fuzzyship.cli import main


def restarted_solution(rate, t, u0, edges=(), *, rtol=1e-12, atol=1e-14, pieces=None):
    """The solution at the times ``t`` [s] of ``u' = rate(tt, u, mid)`` from ``u0`` [m/s].

    The integration restarts at every time of ``edges`` inside ``t``; ``mid`` is the
    midpoint of the piece being integrated, so a force that jumps at an edge can be
    evaluated on the piece's own side of it. ``pieces`` limits each step to a fraction
    ``1/pieces`` of its piece (for forces that change between outputs).
    """
    t = np.asarray(t, dtype=float)
    cuts = np.unique(np.concatenate([[t[0], t[-1]], [e for e in edges if t[0] < e < t[-1]]]))
    out = np.empty(t.size)
    out[0] = u0
    y = float(u0)
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        mid = 0.5 * (a + b)
        inside = (t > a) & (t <= b)

        def rhs(tt, yy, mid=mid):
            return [rate(tt, yy[0], mid)]

        ends = t[inside]
        with_end = ends.size == 0 or ends[-1] != b
        t_eval = np.concatenate([ends, [b]]) if with_end else ends
        step = {} if pieces is None else {"max_step": (b - a) / pieces}
        sol = solve_ivp(rhs, (a, b), [y], method="DOP853", rtol=rtol, atol=atol,
                        t_eval=t_eval, **step)
        assert sol.status == 0, sol.message
        out[inside] = sol.y[0, :ends.size]
        y = float(sol.y[0, -1])
    return out


def run(capsys, *argv):
    """``fuzzyship`` with ``argv`` in-process: ``(exit code, stdout, stderr)``."""
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(err, *needles):
    """``err`` is one line, no traceback, containing every needle."""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in lines[0], lines[0]


def stress_module():
    """``benchmarks/stress.py`` as a module, to rerun one batch: ``run_batch(seed, n)``."""
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "stress.py"
    spec = importlib.util.spec_from_file_location("fuzzyship_stress", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses and pickling look modules up by name
    spec.loader.exec_module(module)
    return module
