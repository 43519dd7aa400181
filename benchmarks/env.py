"""Throughput of ``fuzzyship.envs.SurgeSpeedVectorEnv``: scenario-steps per second.

1,000 container-ship scenarios, ``dt`` = 1 s, random actions (uniform on the lower
70 % of the action box, so that few scenarios leave the range), next-step autoreset.
Each vector step advances the nominal speed and both guaranteed bounds of every
scenario. Measured for ``action="thrust"`` and ``action="shaft_speed"``.

Baseline in the same process: a hand-written vectorised numpy RK4 step (one RK4
step per ``dt``) on the *exact* ODE ``m du/dt = T - model.curve(u)`` for the same
1,000 scenarios and the same actions; for a shaft speed with the propeller's net thrust at the
stage speed. It gives no bounds and no checks: it is what a user would write for a
bare plant. The printed ratio is the environment's throughput over the baseline's.
Target: >= 1e5 scenario-steps/s for the environment.

    python benchmarks/env.py
    python benchmarks/env.py --quick
"""

from __future__ import annotations

import time

import numpy as np
from _common import CONTAINER, machine, parser

from fuzzyship.config import load_model


def rk4_baseline(model, action):
    """One RK4 step of ``dt`` on the exact ODE for all scenarios, numpy arrays."""
    m = model.total_mass
    curve = model.curve
    prop = model.propeller
    lo, hi = model.speed_range

    def step(u, command, dt):
        if action == "thrust":
            def f(x):
                return (command - curve(x)) / m
        else:
            n = command  # [rev/s]

            def f(x):
                return (prop.net_thrust(x, n) - curve(x)) / m
        k1 = f(u)
        k2 = f(u + 0.5 * dt * k1)
        k3 = f(u + 0.5 * dt * k2)
        k4 = f(u + dt * k3)
        return np.clip(u + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4), lo, hi)

    return step


def measure(model, action, n, steps, dt, seed=0):
    from fuzzyship.envs import SurgeSpeedVectorEnv

    venv = SurgeSpeedVectorEnv(model, n, dt=dt, action=action, reference=(2.0, 15.0),
                               u0=(0.0, 14.0), max_episode_steps=500)
    low, high = venv.single_action_space.low[0], venv.single_action_space.high[0]
    rng = np.random.default_rng(seed)
    actions = rng.uniform(low, low + 0.7 * (high - low), (steps, n, 1))
    venv.reset(seed=seed)
    venv.step(actions[0])  # warm-up: first-use compilation
    ended = 0
    tic = time.perf_counter()
    for k in range(steps):
        _, _, term, trunc, _ = venv.step(actions[k])
        ended += int(term.sum())
    env_s = time.perf_counter() - tic

    step = rk4_baseline(model, action)
    u = rng.uniform(0.0, 14.0, n)
    step(u, actions[0, :, 0], dt)
    tic = time.perf_counter()
    for k in range(steps):
        u = step(u, actions[k, :, 0], dt)
    base_s = time.perf_counter() - tic
    return n * steps / env_s, n * steps / base_s, ended


def main():
    ap = parser(__doc__)
    ap.add_argument("--scenarios", type=int, default=1000)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--dt", type=float, default=1.0, help="[s]")
    args = ap.parse_args()
    n, steps = (50, 5) if args.quick else (args.scenarios, args.steps)
    model = load_model(CONTAINER)
    print(machine())
    print(f"container ship, {n} scenarios x {steps} steps, dt = {args.dt} s")
    print(f"{'action':<12}{'env [steps/s]':>16}{'numpy RK4 [steps/s]':>22}{'ratio':>8}"
          f"{'exits':>7}")
    for action in ("thrust", "shaft_speed"):
        env_rate, base_rate, ended = measure(model, action, n, steps, args.dt)
        print(f"{action:<12}{env_rate:>16,.0f}{base_rate:>22,.0f}{env_rate / base_rate:>8.2g}"
              f"{ended:>7}")


if __name__ == "__main__":
    main()
