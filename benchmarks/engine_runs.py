"""The engine's before/after runs: the README's tables of what an engine change bought.

Run it in fresh processes of two commits, alternately, on the same machine (a git
worktree of the older commit, with its own ``NUMBA_CACHE_DIR`` and ``PYTHONPATH``
pointing at its ``src``); each figure is the best of ``--repeat`` runs after an untimed
warm-up. No baseline: the two commits are each other's.

- **batch**: the sizes of ``batch.py`` (10,000 scenarios x 2,000 outputs over 1,000 s,
  thrust samples with a step at mid-time), nominal and bounds, with each ``outputs``.
- **closed loop**: the sizes of ``closed_loop.py`` (1,000 scenarios, 601 outputs over
  600 s, ``outputs="all"``) with the vectorised Python law, the same as a ``numba.njit``
  law, and the built-in ``SpeedFeedback``; and the Python law on one scenario.
- **per step** (``--per-step``): ns per accepted integration step of one line (nominal,
  or the lower bound with its proved margin), one thread, ``outputs="final"`` and
  ``"all"``, thrust samples and ``SpeedFeedback``, through ``simulate.run_lines``.
- **results** (``--results FILE``): every result array (nominal, lower, upper, margin,
  final, minimum, maximum, steps, rigour) of six kinds of force (a constant, thrust
  samples, ``SpeedFeedback``, a Python law, an njit law, a second model) and the three
  output modes, saved to an ``.npz``; ``--compare A B`` says which arrays of two such
  files differ. An engine change that claims the same bits is checked this way.

    python benchmarks/engine_runs.py
    python benchmarks/engine_runs.py --per-step
    python benchmarks/engine_runs.py --results after.npz
    python benchmarks/engine_runs.py --compare before.npz after.npz
"""

from __future__ import annotations

import numba
import numpy as np
from _common import CONTAINER, ROOT, machine, parser, start_speeds, timed
from batch import scenarios

from fuzzyship import engine
from fuzzyship.config import load_model
from fuzzyship.controllers import SpeedFeedback
from fuzzyship.programme import as_drive
from fuzzyship.simulate import run_lines


def python_law(t, u):
    """closed_loop.py's law, vectorised for numpy."""
    return np.clip(2e6 * (10.0 - u), 0.0, 1.5e6)


@numba.njit
def njit_law(t, u):
    """The same law as a numba.njit function of two floats."""
    return min(max(2e6 * (10.0 - u), 0.0), 1.5e6)


def best(fn, repeat):
    fn()  # warm-up: compiles, or loads the cache
    return timed(fn, repeat)


def runs(model, args):
    n, nt = (200, 200) if args.quick else (10_000, 2_000)
    t, u0, _, _, _, samples = scenarios(model, n, nt, 1_000.0)
    out = {}
    for mode in ("all", "final", "summary"):
        out[f"batch, outputs={mode!r}"] = best(
            lambda mode=mode: model.simulate(samples, t, u0, outputs=mode), args.repeat)
    k = 50 if args.quick else 1_000
    tc = np.linspace(0.0, 600.0, 601)
    uc = start_speeds(np.random.default_rng(0), k)
    feedback = SpeedFeedback(model, 10.0, 2e6, thrust_limits=(0.0, 1.5e6))
    for name, law in (("Python law", python_law), ("njit law", njit_law),
                      ("SpeedFeedback", feedback)):
        out[f"closed loop, {name}"] = best(
            lambda law=law: model.simulate(law, tc, uc, outputs="all"), args.repeat)
    out["closed loop, Python law, 1 scenario"] = best(
        lambda: model.simulate(python_law, tc, uc[:1]), max(args.repeat, 5))
    for name, seconds in out.items():
        print(f"{name:40s} {seconds * 1e3:9.1f} ms")


def per_step(model, args):
    numba.set_num_threads(1)
    n = 300 if args.quick else 3_000
    t, u0, _, _, _, samples = scenarios(model, n, 2_000, 1_000.0)
    tc = np.linspace(0.0, 600.0, 601)
    feedback = SpeedFeedback(model, 10.0, 2e6, thrust_limits=(0.0, 1.5e6))
    for label, thrust, times in (("thrust samples", samples, t), ("SpeedFeedback", feedback, tc)):
        drive = as_drive(model, thrust, None, times, n)
        for line, name in ((0, "nominal"), (1, "lower bound")):
            for mode, mode_name in ((engine.OUT_FINAL, "final"), (engine.OUT_ALL, "all")):
                box = {}

                def run(drive=drive, times=times, line=line, mode=mode, box=box):
                    box["res"] = run_lines(model, drive, times, u0, lines=(line,), mode=mode)[2]

                seconds = best(run, args.repeat)
                steps = box["res"][..., 7].sum()
                what = f"{label}, {name}, outputs={mode_name!r}"
                print(f"{what:48s} {seconds / steps * 1e9:6.0f} ns per step "
                      f"({steps / n:.1f} steps each)")


def results(model, path):
    rng = np.random.default_rng(1)
    t = np.linspace(0.0, 600.0, 601)
    u0 = rng.uniform(0.0, 14.0, 200)
    cyber = load_model(ROOT / "configs" / "cybership2.yaml")
    cases = {
        "constant": (model, 8e5, t, u0),
        "samples": (model, rng.uniform(0.0, 1.5e6, (200, 601)), t, u0),
        "SpeedFeedback": (model, SpeedFeedback(model, 10.0, 2e6, thrust_limits=(0, 1.5e6)),
                          t, u0),
        "python": (model, python_law, t, u0),
        "njit": (model, njit_law, t, u0),
        "cybership2": (cyber, 2.0, np.linspace(0.0, 100.0, 333), rng.uniform(0.0, 0.9, 50)),
    }
    arrays = {}
    for name, (ship, thrust, times, speeds) in cases.items():
        for mode in ("all", "summary", "final"):
            res = ship.simulate(thrust, times, speeds, outputs=mode)
            for field in ("nominal", "lower", "upper", "numerical_margin", "steps",
                          "rigorous"):
                value = getattr(res, field)
                if value is not None:
                    arrays[f"{name}.{mode}.{field}"] = np.asarray(value, dtype=float)
            for field in ("final", "minimum", "maximum"):
                lines = getattr(res, field)
                for line in ("nominal", "lower", "upper") if lines is not None else ():
                    arrays[f"{name}.{mode}.{field}.{line}"] = np.asarray(
                        getattr(lines, line), dtype=float)
            arrays[f"{name}.{mode}.exits"] = np.array([str(e) for e in res.exits])
    np.savez(path, **arrays)
    print(f"{len(arrays)} arrays written to {path}")


def compare(first, second):
    a, b = np.load(first), np.load(second)
    if set(a) != set(b):
        print(f"the files hold different arrays: {sorted(set(a) ^ set(b))}")
        return 1
    differ = [k for k in sorted(a) if not np.array_equal(
        a[k], b[k], equal_nan=a[k].dtype.kind not in "US")]
    print(f"{len(differ)} of {len(a)} arrays differ" + (f": {differ}" if differ else
                                                         " (the same to the bit)"))
    return 1 if differ else 0


def main():
    ap = parser(__doc__)
    ap.add_argument("--repeat", type=int, default=3, help="best of this many timed runs")
    ap.add_argument("--per-step", action="store_true", help="ns per step, one thread")
    ap.add_argument("--results", metavar="FILE", help="save every result array to FILE")
    ap.add_argument("--compare", nargs=2, metavar=("A", "B"),
                    help="which arrays of two --results files differ")
    args = ap.parse_args()
    if args.compare:
        raise SystemExit(compare(*args.compare))
    print(f"machine: {machine()}")
    model = load_model(CONTAINER)
    if args.results:
        results(model, args.results)
    else:
        (per_step if args.per_step else runs)(model, args)


if __name__ == "__main__":
    main()
