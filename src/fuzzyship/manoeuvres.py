"""Thrust programmes used to exercise a model: the standard manoeuvre set.

A :class:`Manoeuvre` is a piecewise-linear thrust [N] or shaft-speed [rev/s]
programme with a start speed. (A YAML file gives shaft speeds in rev/min; the loader
converts them, :mod:`fuzzyship.config`.) :func:`standard_manoeuvres` derives, from a model alone,
the set that ``fuzzyship simulate`` and the tuner use: acceleration from rest, steps
between the manoeuvring and sea regimes, and a stop with zero thrust.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ParameterError, check_finite, check_positive, warn_deprecated

__all__ = ["Manoeuvre", "KINDS", "standard_manoeuvres", "time_constant"]

#: What a manoeuvre's values are: net thrust [N] or shaft speed [rev/s].
KINDS = ("thrust", "shaft_speed")

_RPM_KIND = ("Manoeuvre kind='rpm' [rev/min] is deprecated: pass kind='shaft_speed' with "
             "the values divided by 60 [rev/s] (fuzzyship.propulsion.rpm_to_rev_per_s)")


@dataclass(frozen=True)
class Manoeuvre:
    """A thrust or shaft-speed programme.

    Attributes
    ----------
    name : str
    kind : {'thrust', 'shaft_speed'}
        ``values`` are net thrust [N] or shaft speed [rev/s]. The deprecated ``'rpm'``
        (values in rev/min) still works, with a
        :class:`~fuzzyship.errors.DeprecatedSpellingWarning`; :meth:`inputs` turns it
        into ``shaft_speed`` [rev/s].
    times : tuple of float
        Corner times [s] of the piecewise-linear programme (held after the last),
        non-decreasing; a time given twice is a jump from its first value to its second.
    values : tuple of float
        Programme values at ``times``: net thrust [N] or shaft speed [rev/s], as
        ``kind`` says.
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
        if not isinstance(self.name, str) or not self.name.strip():
            raise ParameterError(f"manoeuvre name must be a non-empty string, got {self.name!r}")
        if self.kind == "rpm":
            warn_deprecated(_RPM_KIND)
        elif self.kind not in KINDS:
            raise ParameterError(
                f"manoeuvre {self.name!r}: kind must be 'thrust' or 'shaft_speed', got "
                f"{self.kind!r}"
            )
        times = check_finite(f"manoeuvre {self.name!r} times", self.times)
        values = check_finite(f"manoeuvre {self.name!r} values", self.values)
        if times.ndim != 1 or times.shape != values.shape or times.size == 0:
            raise ParameterError(
                f"manoeuvre {self.name!r}: times and values need equal, non-zero lengths, "
                f"got {len(self.times)} and {len(self.values)}"
            )
        if times[0] < 0 or np.any(np.diff(times) < 0) or np.any(times[2:] == times[:-2]):
            raise ParameterError(
                f"manoeuvre {self.name!r}: times must start >= 0 s and never decrease (a "
                f"time given twice is a jump, never three times), got {list(self.times)!r}"
            )
        u0 = float(check_finite(f"manoeuvre {self.name!r} u0", self.u0))
        duration = check_positive(f"manoeuvre {self.name!r} duration", self.duration)
        object.__setattr__(self, "times", tuple(times.tolist()))
        object.__setattr__(self, "values", tuple(values.tolist()))
        object.__setattr__(self, "u0", u0)
        object.__setattr__(self, "duration", duration)

    def as_programme(self):
        """The programme as a :class:`~fuzzyship.programme.Programme` of its corners.

        Give it as ``thrust=`` [N] or, for ``kind == 'shaft_speed'``, as
        ``shaft_speed=`` [rev/s]; :meth:`inputs` does that for you.
        """
        from .programme import Programme

        return Programme(self.times, self.values)

    def programme(self, t):
        """The programme value (thrust [N] or shaft speed [rev/s]) at times ``t`` [s]:
        linear between the corners, held before the first and after the last, and
        right-continuous at a jump (a repeated time)."""
        return self.as_programme()(t)

    @property
    def corners(self) -> tuple[float, ...]:
        """Corner times strictly inside ``(0, duration)`` [s], where the programme kinks
        or jumps (each once)."""
        return tuple(sorted({x for x in self.times if 0.0 < x < self.duration}))

    def grid(self, steps: int = 801) -> np.ndarray:
        """``steps`` uniform times over ``[0, duration]`` [s] plus every corner time, so
        that a piecewise-linear interpolation of the samples is the programme itself."""
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 2:
            raise ParameterError(f"steps must be an integer >= 2, got {steps!r}")
        return np.union1d(np.linspace(0.0, self.duration, int(steps)), self.corners)

    def inputs(self, steps: int = 801):
        """``(t, {kind: programme})`` ready for ``model.simulate(t=t, u0=..., **inputs)``.

        ``t`` is :meth:`grid`: uniform, plus the corner times; the input is the
        :class:`~fuzzyship.programme.Programme` itself, so a jump stays a jump. The key
        is ``'thrust'`` [N] or ``'shaft_speed'`` [rev/s] (also for the deprecated kind
        ``'rpm'``, whose values are converted).

        Parameters
        ----------
        steps : int
            Number of uniform times, at least 2 (as for :meth:`grid`).
        """
        programme = self.as_programme()
        if self.kind == "rpm":
            from .programme import rpm_as_shaft_speed

            return self.grid(steps), {"shaft_speed": rpm_as_shaft_speed(programme)}
        return self.grid(steps), {self.kind: programme}


def time_constant(model, speed: float) -> float:
    """``m u / R(u)`` [s]: how long the ship takes to shed or gain speed near ``u``."""
    r = float(model.thrust_for_speed(speed))
    return model.total_mass * abs(speed) / max(abs(r), 1e-300)


def standard_manoeuvres(model) -> tuple[Manoeuvre, ...]:
    """Acceleration from rest, regime steps and a zero-thrust stop for ``model``.

    Speeds are chosen inside the range so that the guaranteed bounds stay in it:
    the manoeuvring speed at 35 % and the sea speed at 85 % of the way from rest
    (``max(low, 0)``) to the top speed. Each runs for six time constants at the sea
    speed. A range that does not include zero speed cannot hold a stop; there the
    third manoeuvre is a "slow down" from the sea to the manoeuvring speed instead.

    Parameters
    ----------
    model : SurgeModel
        The model whose speed range, resistance and mass set the speeds, thrusts and
        durations.

    Returns
    -------
    tuple of Manoeuvre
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
        Manoeuvre("stop", "thrust", (0.0,), (0.0,), fast, dur) if rest <= 0.0
        else Manoeuvre("slow down", "thrust", (0.0,), (t_slow,), fast, dur),
    )
