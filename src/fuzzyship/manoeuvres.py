"""Thrust programmes used to exercise a model: the standard manoeuvre set.

A :class:`Manoeuvre` is a piecewise-linear thrust [N] or shaft-speed [rev/min]
programme with a start speed. :func:`standard_manoeuvres` derives, from a model alone,
the set that ``fuzzyship simulate`` and the tuner use: acceleration from rest, steps
between the manoeuvring and sea regimes, and a stop with zero thrust.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ParameterError

__all__ = ["Manoeuvre", "standard_manoeuvres", "time_constant"]


@dataclass(frozen=True)
class Manoeuvre:
    """A thrust or rpm programme.

    Attributes
    ----------
    name : str
    kind : {'thrust', 'rpm'}
        ``values`` are net thrust [N] or shaft speed [rev/min].
    times : tuple of float
        Corner times [s] of the piecewise-linear programme (held after the last).
    values : tuple of float
        Programme values at ``times``.
    u0 : float
        Initial speed [m/s].
    duration : float
        Simulated time [s].
    """

    name: str
    kind: str
    times: tuple[float, ...]
    values: tuple[float, ...]
    u0: float
    duration: float

    def __post_init__(self):
        if self.kind not in ("thrust", "rpm"):
            raise ParameterError(f"manoeuvre kind must be 'thrust' or 'rpm', got {self.kind!r}")
        if len(self.times) != len(self.values) or not self.times:
            raise ParameterError(
                f"manoeuvre {self.name!r}: times and values need equal, non-zero lengths"
            )

    def inputs(self, steps: int = 801):
        """``(t, {kind: samples})`` ready for ``model.simulate(t=t, u0=..., **inputs)``."""
        t = np.linspace(0.0, self.duration, steps)
        return t, {self.kind: np.interp(t, self.times, self.values)}


def time_constant(model, speed: float) -> float:
    """``m u / R(u)`` [s]: how long the ship takes to shed or gain speed near ``u``."""
    r = float(model.thrust_for_speed(speed))
    return model.total_mass * abs(speed) / max(abs(r), 1e-300)


def standard_manoeuvres(model) -> tuple[Manoeuvre, ...]:
    """Acceleration from rest, regime steps and a zero-thrust stop for ``model``.

    Speeds are chosen inside the range so that the guaranteed bounds stay in it:
    the manoeuvring speed at 35 % and the sea speed at 85 % of the top speed.
    """
    lo, hi = model.speed_range
    rest = min(max(lo, 0.0), hi)
    top = hi if hi > 0 else lo
    slow, fast = rest + 0.35 * (top - rest), rest + 0.85 * (top - rest)
    t_slow, t_fast = (float(model.thrust_for_speed(u)) for u in (slow, fast))
    tau = time_constant(model, fast)
    dur = 6.0 * tau
    return (
        Manoeuvre("acceleration", "thrust", (0.0,), (t_fast,), rest, dur),
        Manoeuvre("regime steps", "thrust", (0.0, dur / 2, dur / 2 + 1e-9 * dur),
                  (t_fast, t_fast, t_slow), slow, dur),
        Manoeuvre("stop", "thrust", (0.0,), (0.0,), fast, dur),
    )
