"""Stress test of the guaranteed speed bounds: many random models, thrusts and starts.

Run as ``python benchmarks/stress.py --cases 10000`` (not collected by pytest). Every
case is one scenario of a random :class:`~fuzzyship.model.SurgeModel`:

* curve: power law (exponent 1.2-3.5), odd cubic polynomial, or a PCHIP table with
  humps (near-flat stretches) and inflections; a third of the ranges go astern
  (speed range across zero);
* regimes: 1-4 overlapping ``trapmf``/``trimf`` shapes (no gaps), or ``gaussmf``
  shapes, or a trapezoid chain with an extra ``gaussmf`` on top; random tolerance;
* thrust: per-scenario constants (random, or "touch": steady speeds where a blended
  bound nearly touches R, the tightest enclosure), sampled programmes ``(n, len(t))``, callables of
  time, a saturated proportional speed controller ``f(t, u)`` (state feedback), and a
  propeller driven by ``rpm=`` (thrust falls with speed: feedback again).

Scenarios of one model run as one vectorised ``simulate`` call (``u0`` of shape
``(n,)``). Programmes keep the *true* speed inside the range (thrust stays between
``R(low)`` and ``R(high)`` at the range ends), so the exact solution always exists;
a *bound* may still leave the range, which ``simulate`` reports (domain exits) and
where nothing is checked.

The exact speed comes from an independent ``scipy.integrate.solve_ivp`` (DOP853) on
``model.curve``: all scenarios of a model form one decoupled system, solved with
``rtol = 1e-10/sqrt(n)`` so that each scenario meets ``rtol 1e-10`` even though
solve_ivp controls the RMS of the error over the components, and restarted at the
corners of sampled programmes (stepping through a corner costs accuracy: 400 corners
cost DOP853 about 1e-8 m/s in a measured case). A point is *checked*
where ``result.valid``; it is a *violation* when ``lower - slack > exact`` or
``exact > upper + slack`` with ``slack = 1e-9 * max(1, |u|)``, ten times the
reference's own tolerance. The worst margin is ``min(exact - lower, upper - exact)``
over all checked points (negative would be a violation before slack).
"""

from __future__ import annotations

import argparse
import math
import multiprocessing
import os
import time
import warnings

import numpy as np
from scipy.integrate import solve_ivp

from fuzzyship.curves import PolynomialResistance, PowerLaw, TabulatedResistance
from fuzzyship.errors import DomainWarning, ParameterError
from fuzzyship.linearize import linearize
from fuzzyship.membership import Membership
from fuzzyship.model import Regime, SurgeModel
from fuzzyship.propulsion import Propeller

REF_RTOL = 1e-10
SLACK = 1e-9
PROGRAMMES = ("constant", "touch", "samples", "time", "controller", "rpm")


# -- random models ------------------------------------------------------------------


def random_curve(rng, lo, hi):
    kind = rng.choice(["power", "polynomial", "table"], p=[0.4, 0.2, 0.4])
    if kind == "power":
        return PowerLaw(10 ** rng.uniform(0, 4), rng.uniform(1.2, 3.5))
    if kind == "polynomial":
        c = 10 ** rng.uniform(-1, 2, size=3) * (rng.random(3) < 0.8)
        c[rng.integers(3)] = 10 ** rng.uniform(-1, 2)  # at least one term
        return PolynomialResistance(tuple(c))
    # a table on exactly [lo, hi]: increments of c*u|u| scaled by random factors make
    # humps (nearly flat stretches) and inflections in the PCHIP interpolant
    k = int(rng.integers(6, 13))
    inner = np.sort(rng.uniform(lo, hi, k - 2))
    speed = np.unique(np.concatenate([[lo], inner, [hi]]))
    base = 10 ** rng.uniform(0, 3) * speed * np.abs(speed)
    steps = np.diff(base) * np.exp(rng.uniform(-2.5, 1.0, len(speed) - 1))
    steps = np.maximum(steps, 1e-6 * np.max(steps))
    force = np.concatenate([[0.0], np.cumsum(steps)])
    force -= np.interp(0.0, speed, force) if lo < 0 else 0.0
    return TabulatedResistance(speed, force)


def _chain(rng, lo, hi, k):
    """``k`` trapezoids/triangles with overlapping ramps between neighbours."""
    w = hi - lo
    cuts = np.sort(rng.uniform(lo + 0.1 * w, hi - 0.1 * w, k - 1))
    edges = np.concatenate([[lo], cuts, [hi]])
    ramps = []  # (fall of the left regime, rise of the right one)
    for i, x in enumerate(cuts):
        room = 0.45 * min(x - edges[i], edges[i + 2] - x)
        v = np.sort(x + rng.uniform(-room, room, 4))
        if len(np.unique(v)) < 4:
            v = x + room * np.array([-0.9, -0.3, 0.3, 0.9])
        pairs = [((v[0], v[2]), (v[1], v[3])), ((v[1], v[3]), (v[0], v[2])),
                 ((v[0], v[3]), (v[1], v[2])), ((v[1], v[2]), (v[0], v[3]))]
        ramps.append(pairs[int(rng.integers(4))])
    out = []
    for i in range(k):
        a, b = (lo, lo) if i == 0 else ramps[i - 1][1]
        c, d = (hi, hi) if i == k - 1 else ramps[i][0]
        if 0 < i < k - 1 and rng.random() < 0.5 and b < c:
            out.append(Membership("trimf", (a, 0.5 * (b + c), d)))
        else:
            out.append(Membership("trapmf", (a, b, c, d)))
    return out


def random_memberships(rng, lo, hi):
    k = int(rng.integers(1, 5))
    style = rng.choice(["chain", "gauss", "mixed"], p=[0.6, 0.2, 0.2])
    w = hi - lo
    if style == "gauss":
        k = max(k, 2)
        means = np.linspace(lo, hi, k) + rng.uniform(-0.1, 0.1, k) * w / k
        sig = rng.uniform(0.6, 1.5) * w / (k - 1)
        return [Membership("gaussmf", (float(m), float(sig))) for m in means]
    mfs = _chain(rng, lo, hi, k)
    if style == "mixed":
        mfs.append(Membership("gaussmf", (rng.uniform(lo, hi), rng.uniform(0.05, 0.5) * w)))
    return mfs


def random_model(rng):
    hi = 10 ** rng.uniform(-0.5, 1.3)
    lo = -hi * rng.uniform(0.1, 0.6) if rng.random() < 1 / 3 else hi * rng.uniform(0, 0.4)
    curve = random_curve(rng, lo, hi)
    whole = linearize(curve, lo, hi).speed_band  # 0 for a linear R: one exact rule
    tol = (whole or 0.01 * (hi - lo)) * 10 ** rng.uniform(-1.3, 0.3)
    mfs = random_memberships(rng, lo, hi)
    regimes = [Regime(f"r{i}", mf) for i, mf in enumerate(mfs)]
    r_hi = float(curve(hi))
    diameter = (r_hi / (1025.0 * 0.5 * 4.0)) ** 0.25  # ~R(hi) of bollard pull at 2 rev/s
    prop = Propeller(diameter, (0.5, -rng.uniform(0.1, 0.6)), wake_fraction=0.2,
                     thrust_deduction=0.15)
    return SurgeModel(mass=10 ** rng.uniform(0, 6), curve=curve, speed_range=(lo, hi),
                      tolerance=tol, regimes=regimes, propeller=prop)


# -- random thrust programmes ---------------------------------------------------------


class Programme:
    """Thrust of ``n`` scenarios: the ``simulate`` arguments and each scenario's ``T(t, u)``."""

    def __init__(self, rng, model, kind, n, t):
        self.kind, self.t, self.model = kind, t, model
        lo, hi = model.speed_range
        curve = model.curve
        w = hi - lo

        def speeds(size):
            return rng.uniform(lo + 0.02 * w, hi - 0.02 * w, size)

        if kind == "constant":
            self.values = curve(speeds(n))
        elif kind == "touch":
            # the tightest case: steady speeds where a blended bound (nearly) touches R,
            # so a bound and the exact speed converge to the same equilibrium
            grid = np.linspace(lo, hi, 4001)
            r = curve(grid)
            r_lo, r_hi = model.resistance_bounds(grid)
            gap = np.minimum(r - r_lo, r_hi - r)
            inner = (grid > lo + 0.01 * w) & (grid < hi - 0.01 * w)
            close = grid[inner][np.argsort(gap[inner])[: max(4, n // 4)]]
            self.values = curve(rng.choice(close, n))
        elif kind == "samples":
            level = curve(speeds((n, 4)))
            corner = np.sort(rng.uniform(t[0], t[-1], (n, 3)), axis=1)
            self.values = np.stack([np.interp(t, np.concatenate([[t[0]], c]), lv)
                                    for c, lv in zip(corner, level, strict=True)])
        elif kind == "time":
            ua, ub = np.sort(speeds((2, n)), axis=0)
            self.base, self.amp = curve(ua), curve(ub) - curve(ua)
            self.omega = rng.uniform(0.5, 6.0, n) * 2 * np.pi / (t[-1] - t[0])
            self.phase = rng.uniform(0, 2 * np.pi, n)
        elif kind == "controller":
            self.u_ref = speeds(n)
            t_lo, t_hi = np.sort(curve(speeds((2, n))), axis=0)
            self.t_min, self.t_max = np.minimum(t_lo, curve(self.u_ref)), np.maximum(
                t_hi, curve(self.u_ref))
            slope = np.maximum(curve.derivative(self.u_ref), (curve(hi) - curve(lo)) / w)
            self.gain = slope * 10 ** rng.uniform(-0.3, 1.3, n)
        elif kind == "rpm":
            prop = model.propeller
            targets = speeds((n, 2))
            rev = prop.shaft_speed_for(targets, curve(targets))  # steady at each target
            corner = np.sort(rng.uniform(t[0], t[-1], n))
            self.values = 60.0 * np.stack(
                [np.interp(t, [t[0], c, c + 0.05 * (t[-1] - t[0])], [r[0], r[0], r[1]])
                 for c, r in zip(corner, rev, strict=True)])
        else:  # pragma: no cover
            raise ValueError(kind)

    def kwargs(self):
        if self.kind in ("constant", "touch", "samples"):
            return {"thrust": self.values}
        if self.kind == "rpm":
            return {"rpm": self.values}
        if self.kind == "time":
            return {"thrust": lambda tt, u: self.base + self.amp * (
                0.5 + 0.5 * np.sin(self.omega * tt + self.phase))}
        return {"thrust": lambda tt, u: np.clip(
            self.model.curve(self.u_ref) + self.gain * (self.u_ref - u), self.t_min, self.t_max)}

    def corners(self):
        """Interior sample times where a programme sampled on ``t`` changes slope."""
        if self.kind not in ("samples", "rpm"):
            return np.empty(0)
        slope = np.diff(self.values, axis=-1) / np.diff(self.t)
        jump = np.abs(np.diff(slope, axis=-1)) > 1e-12 * (np.max(np.abs(slope)) + 1e-300)
        return self.t[1:-1][np.any(jump, axis=0)]

    def thrust(self, tt, u):
        """Thrust [N] of every scenario at time ``tt`` and speeds ``u`` (shape (n,))."""
        if self.kind in ("constant", "touch"):
            return self.values
        if self.kind == "samples":
            return np.array([np.interp(tt, self.t, v) for v in self.values])
        if self.kind == "rpm":
            n = np.array([np.interp(tt, self.t, v) for v in self.values]) / 60.0
            return self.model.propeller.net_thrust(u, n)
        return self.kwargs()["thrust"](tt, u)


def reference(model, programme, t, u0):
    """Exact speeds of all scenarios, one decoupled system (see the module notes).

    Programmes sampled on ``t`` have corners at some sample times; the integration is
    restarted there, since stepping through a corner costs accuracy.
    """
    curve, m = model.curve, model.total_mass
    dlo, dhi = curve.domain
    n = len(u0)
    scale = max(1.0, *(abs(x) for x in model.speed_range))

    def rhs(tt, y):
        # stages may poke past a table's end when u0 sits on it; the true speed never does
        return (programme.thrust(tt, y) - curve(np.clip(y, dlo, dhi))) / m

    edges = np.concatenate([[t[0]], programme.corners(), [t[-1]]])
    out, y0 = np.empty((n, len(t))), np.asarray(u0, dtype=float)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        sel = (t >= a) & (t <= b)
        sol = solve_ivp(rhs, (a, b), y0, method="DOP853", t_eval=t[sel], dense_output=True,
                        rtol=REF_RTOL / math.sqrt(n), atol=1e-13 * scale)
        if sol.status != 0:
            raise RuntimeError(sol.message)
        out[:, sel] = sol.y
        y0 = sol.sol(b)
    return out


# -- the run -----------------------------------------------------------------------------


def run_batch(seed, n):
    """One random model with ``n`` scenarios; returns the counts of this batch."""
    rng = np.random.default_rng(seed)
    refused = -1
    model = None
    while model is None:
        refused += 1
        try:
            model = random_model(rng)
        except ParameterError as exc:
            # automatic rule nodes refused for a table whose band does not grow with
            # the interval (partition.rule_nodes assumes it does); nothing else may fail
            if "not increasing" not in str(exc) and "above tolerance" not in str(exc):
                raise
            model = None
    lo, hi = model.speed_range
    slopes = [r.slope for r in model.rules]
    tau = model.total_mass / float(np.median(slopes))
    t = np.linspace(0.0, tau * rng.uniform(1.0, 6.0), int(rng.integers(30, 120)))
    kind = PROGRAMMES[int(rng.integers(len(PROGRAMMES)))]
    prog = Programme(rng, model, kind, n, t)
    u0 = rng.uniform(lo, hi, n)
    u0[rng.random(n) < 0.1] = lo
    u0[rng.random(n) < 0.1] = hi
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DomainWarning)
        res = model.simulate(t=t, u0=u0, **prog.kwargs())
    exact = reference(model, prog, t, u0)
    valid = res.valid
    slack = SLACK * np.maximum(1.0, np.abs(exact))
    bad = valid & ((res.lower - exact > slack) | (exact - res.upper > slack))
    # worst margin after t0 (at t0 all three speeds are u0 and the margin is 0)
    margin = np.minimum(exact - res.lower, res.upper - exact) / np.maximum(1.0, np.abs(exact))
    later = valid[:, 1:]
    exited = {e.scenario for e in res.exits if e.trajectory in ("lower", "upper")}
    inside = (res.nominal >= res.lower) & (res.nominal <= res.upper)
    return {
        "seed": seed,
        "refused": refused,
        "kind": kind,
        "cases": n,
        "checked": int(valid.sum()),
        "violations": int(bad.sum()),
        "exits": len(exited),
        "warned": any(issubclass(w.category, DomainWarning) for w in caught) == bool(res.exits),
        "other_warnings": sorted({f"{w.category.__name__}: {str(w.message)[:100]}"
                                  for w in caught if not issubclass(w.category, DomainWarning)}),
        "worst": float(np.min(margin[:, 1:][later])) if later.any() else math.inf,
        "model": repr(model),
        "nominal_inside": bool(np.all(inside | ~valid)),
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=10_000, help="number of scenarios")
    parser.add_argument("--batch", type=int, default=20, help="scenarios per random model")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--seed", type=int, default=20130275)
    args = parser.parse_args(argv)
    sizes = [args.batch] * (args.cases // args.batch)
    if args.cases % args.batch:
        sizes.append(args.cases % args.batch)
    seeds = np.random.SeedSequence(args.seed).generate_state(len(sizes)).tolist()
    start = time.perf_counter()
    if args.workers > 1:
        with multiprocessing.Pool(args.workers) as pool:
            results = pool.starmap(run_batch, zip(seeds, sizes, strict=True), chunksize=1)
    else:
        results = [run_batch(s, n) for s, n in zip(seeds, sizes, strict=True)]
    elapsed = time.perf_counter() - start
    keys = ("cases", "checked", "violations", "exits", "refused")
    total = {k: sum(r[k] for r in results) for k in keys}
    by_kind = {k: sum(r["cases"] for r in results if r["kind"] == k) for k in PROGRAMMES}
    worst = min(results, key=lambda r: r["worst"])
    mismatch = sum(not r["warned"] for r in results)
    outside = sum(not r["nominal_inside"] for r in results)
    print(f"cases            {total['cases']} ({len(results)} random models; "
          + ", ".join(f"{k} {v}" for k, v in by_kind.items()) + ")")
    print(f"models refused   {total['refused']} at construction (automatic rule nodes of a "
          "hump table: unsorted or over tolerance), redrawn")
    print(f"checked points   {total['checked']}")
    print(f"violations       {total['violations']} (slack {SLACK:g}*max(1,|u|))")
    print(f"domain exits     {total['exits']} scenarios with a bound leaving the range")
    print(f"worst margin     {worst['worst']:.3e} (min of exact-lower, upper-exact over t > t0,"
          " per max(1,|u|))")
    print(f"                 in batch seed {worst['seed']}: {worst['model']}")
    print(f"warning mismatch {mismatch}; batches with nominal outside the bounds {outside}")
    others = sorted({w for r in results for w in r["other_warnings"]})
    print(f"other warnings   {len(others)} distinct" + "".join(f"\n                 {w}"
                                                            for w in others[:10]))
    print(f"elapsed          {elapsed:.1f} s on {args.workers} worker(s)")
    return 1 if total["violations"] or mismatch or outside else 0


if __name__ == "__main__":
    raise SystemExit(main())
