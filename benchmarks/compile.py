"""JIT compilation on first use, with a cold cache and then with a warm one.

The script removes fuzzyship's numba cache files (``*.nbi``/``*.nbc`` in the
``__pycache__`` folders of the installed package, found with
``importlib.util.find_spec('fuzzyship')``, and in the package's folders under
``NUMBA_CACHE_DIR`` or numba's user-wide cache when those are in use). It then times, in
a fresh Python process, the way to a first result: ``import fuzzyship``, loading the
container ship, a small ``model.simulate`` (2 scenarios, constant thrusts, 11 outputs)
and one ``model.step(float, float, 1.0)``; numpy is imported before the clock starts.
A second fresh process repeats it with the cache the first one wrote. Each process
also counts the cache hits and misses of fuzzyship's module-level numba dispatchers.

With ``--isolated-cache`` both processes use a new empty ``NUMBA_CACHE_DIR`` instead,
and nothing in the package's folders is removed (numba looks there first when it is
set).

Target: the cold first result within 5 s, and the compiled code cached across
processes (the warm process compiles nothing: cache hits and no misses).

    python benchmarks/compile.py
    python benchmarks/compile.py --isolated-cache
"""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import CONTAINER, ROOT, machine, parser

CHILD = r"""
import json, sys, time
import numpy as np

stages = {}
tic = time.perf_counter()
import fuzzyship
stages["import fuzzyship"] = time.perf_counter() - tic
from fuzzyship.config import load_model

tic = time.perf_counter()
model = load_model(sys.argv[1])
stages["load container"] = time.perf_counter() - tic
tic = time.perf_counter()
res = model.simulate(np.array([1e6, 5e5]), np.linspace(0.0, 100.0, 11), np.array([5.0, 6.0]))
stages["simulate small"] = time.perf_counter() - tic
tic = time.perf_counter()
model.step(5.0, 1e6, 1.0)
stages["model.step"] = time.perf_counter() - tic

found = {}
try:
    from numba.core.dispatcher import Dispatcher
except ImportError:
    Dispatcher = None
if Dispatcher is not None:
    for name, mod in list(sys.modules.items()):
        if name == "fuzzyship" or name.startswith("fuzzyship."):
            for obj in list(vars(mod).values()):
                if isinstance(obj, Dispatcher):
                    found[id(obj)] = obj
print(json.dumps({
    "stages": stages,
    "dispatchers": len(found),
    "signatures": sum(len(d.signatures) for d in found.values()),
    "hits": sum(sum(d.stats.cache_hits.values()) for d in found.values()),
    "misses": sum(sum(d.stats.cache_misses.values()) for d in found.values()),
}))
"""


def package_dir() -> Path:
    spec = importlib.util.find_spec("fuzzyship")
    if spec is None or not spec.submodule_search_locations:
        raise SystemExit("fuzzyship is not installed")
    return Path(next(iter(spec.submodule_search_locations))).resolve()


def cache_folders(pkg: Path, cache_dir: str | None) -> list[Path]:
    """Where numba may keep fuzzyship's cache: in-tree, NUMBA_CACHE_DIR, user-wide."""
    folders = sorted(pkg.rglob("__pycache__"))
    try:
        from numba.core.caching import _CacheLocator
        from numba.misc.appdirs import AppDirs
    except ImportError:
        return folders
    roots = [Path(cache_dir)] if cache_dir else []
    roots.append(Path(AppDirs(appname="numba", appauthor=False).user_cache_dir))
    sources = {py.parent: py for py in pkg.rglob("*.py")}
    for root in roots:
        for py in sources.values():
            folder = root / _CacheLocator.get_suitable_cache_subpath(str(py))
            if folder.is_dir():
                folders.append(folder)
    return folders


def cache_files(folders) -> list[Path]:
    return sorted(f for d in folders for pattern in ("*.nbi", "*.nbc") for f in d.rglob(pattern))


def run_child(env) -> dict:
    tic = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", CHILD, str(CONTAINER)], cwd=ROOT, env=env,
                          capture_output=True, text=True)
    wall = time.perf_counter() - tic
    if proc.returncode != 0:
        print(proc.stderr[-3000:], file=sys.stderr)
        raise SystemExit(f"the timed process failed (exit code {proc.returncode})")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["process"] = wall
    return out


def describe(label: str, run: dict) -> str:
    stages = ", ".join(f"{k} {v:.2f} s" for k, v in run["stages"].items())
    first = sum(run["stages"].values())
    return (f"{label}: {stages}; first result after {first:.2f} s (whole process "
            f"{run['process']:.2f} s); numba: {run['dispatchers']} dispatchers, "
            f"{run['signatures']} signatures, {run['hits']} cache hits, {run['misses']} misses")


def main():
    ap = parser(__doc__, "accepted for uniformity: the run is already small")
    ap.add_argument("--isolated-cache", action="store_true",
                    help="use a new empty NUMBA_CACHE_DIR instead of removing the package's "
                         "cache files")
    ap.add_argument("--dry-run", action="store_true",
                    help="list the cache files that would be removed, and stop")
    ap.add_argument("--target", type=float, default=5.0, help="cold first-result target [s]")
    args = ap.parse_args()

    env = dict(os.environ)
    pkg = package_dir()
    tmp = None
    if args.isolated_cache:
        tmp = tempfile.mkdtemp(prefix="fuzzyship-numba-cache-")
        env["NUMBA_CACHE_DIR"] = tmp
        folders = [Path(tmp)]
    else:
        folders = cache_folders(pkg, env.get("NUMBA_CACHE_DIR"))
    stale = cache_files(folders)
    if args.dry_run:
        print(f"{len(stale)} numba cache files of fuzzyship ({pkg}):")
        for f in stale:
            print(f"  {f}")
        return
    print(f"machine: {machine()}")
    try:
        for f in stale:
            f.unlink()
        where = tmp if tmp else f"the cache folders of {pkg}"
        print(f"cache: removed {len(stale)} numba cache files; cache in {where}")
        cold = run_child(env)
        written = cache_files(cache_folders(pkg, env.get("NUMBA_CACHE_DIR")) if tmp is None
                              else [Path(tmp)])
        print(describe("cold cache", cold) + f"; {len(written)} cache files now present")
        warm = run_child(env)
        print(describe("warm cache", warm))
    finally:
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)

    t_cold = sum(cold["stages"].values())
    t_warm = sum(warm["stages"].values())
    print(f"target: cold first result <= {args.target:g} s: "
          f"{'met' if t_cold <= args.target else 'NOT met'} ({t_cold:.2f} s)")
    if warm["dispatchers"] == 0:
        print("target: cached across processes: no numba dispatchers found in fuzzyship, "
              "nothing to cache")
    else:
        cached = warm["hits"] > 0 and warm["misses"] == 0
        print(f"target: cached across processes: {'met' if cached else 'NOT met'} (warm "
              f"process: {warm['hits']} hits, {warm['misses']} misses; first result "
              f"{t_cold:.2f} s cold -> {t_warm:.2f} s warm)")


if __name__ == "__main__":
    main()
