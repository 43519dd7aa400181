"""Gymnasium environments: speed tracking on the surge model, with guaranteed bounds.

gymnasium is an optional dependency (``pip install "fuzzyship[rl]"``) and this is the
only module that imports it. Importing the module registers
``fuzzyship/SurgeSpeed-v0`` (both entry points: the single environment and the
vectorised one).

* :class:`SurgeSpeedEnv` is one ship: the agent sets the net thrust [N] or the shaft
  speed [rev/s] every ``dt`` seconds and sees ``[speed, reference speed]`` [m/s].
* :class:`SurgeSpeedVectorEnv` runs ``num_envs`` scenarios of the same ship in
  lock step, with one array-valued :meth:`~fuzzyship.model.SurgeModel.step` call for
  all three lines per step (thrust; one engine run per line for a shaft speed), and gymnasium
  1.x autoreset semantics.
* :func:`step_speeds` is the plant step both use: the nominal speed and the two
  guaranteed bounds, each advanced from its own previous value.

Each step holds the (clipped) action constant for ``dt``. The nominal speed follows
the nominal Takagi-Sugeno line; the lower speed bound follows the line
``'lower_bound'`` (the *upper* resistance line) and the upper speed bound the line
``'upper_bound'`` (the *lower* one). Because every bound restarts from its
own previous value, the pair encloses the speed of the true ship
``m du/dt = T_k - R(u)`` driven by the same actions (comparison principle); each step
moves a bound outward by its numerical margin (for a thrust, the error estimates of
:meth:`SurgeModel.step <fuzzyship.model.SurgeModel.step>`; for a shaft speed or a
family, the run's margin of :func:`fuzzyship.simulate.step_line`, proved for a
propeller whose K_T has degree <= 2), so that the integrator's error (rtol 1e-9) cannot
put it on the wrong side where a line meets R. A model with interval parameters
(:attr:`SurgeModel.uncertainty <fuzzyship.model.SurgeModel.uncertainty>`) has each
bound at its worst case and the nominal at the mid-parameter ship, as in
:func:`fuzzyship.simulate.simulate`: the pair encloses every member of the family (with
a current interval each line's range is shifted by its current, and the observed speed
is over the ground). With ``action="shaft_speed"`` the shaft speed is held, and
each line feels the propeller thrust at its own speed all through the step, so the
bounds enclose the true ship at that shaft speed. A speed that leaves the model's
``speed_range`` ends the episode (``terminated=True``, ``info["status"] ==
"left range"``); nothing is ever continued outside the range.

``action="rpm"`` (actions and ``action_bounds`` in rev/min) is a deprecated spelling of
``action="shaft_speed"`` (rev/s); it still works, with a
:class:`~fuzzyship.errors.DeprecatedSpellingWarning`.

Example
-------
>>> import gymnasium as gym
>>> import fuzzyship.envs                                    # registers the id
>>> env = gym.make("fuzzyship/SurgeSpeed-v0", model="configs/container_ship.yaml",
...                action="shaft_speed", reference=10.0)     # doctest: +SKIP
>>> obs, info = env.reset(seed=0)                            # doctest: +SKIP
>>> obs, reward, terminated, truncated, info = env.step([2.0])  # 2 rev/s  # doctest: +SKIP
>>> info["speed_lower"] <= obs[0] <= info["speed_upper"]     # doctest: +SKIP
True

The module-prefixed id ``gym.make("fuzzyship.envs:fuzzyship/SurgeSpeed-v0", ...)``
imports this module itself, so it works without the explicit import.
``gym.make_vec("fuzzyship/SurgeSpeed-v0", num_envs=1000,
vectorization_mode="vector_entry_point", model=...)`` builds
:class:`SurgeSpeedVectorEnv`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence

import numpy as np

from . import blend, engine
from .errors import (
    ParameterError,
    check_finite,
    check_real,
    install_hint,
    join,
    warn_deprecated,
)
from .model import SurgeModel
from .programme import as_drive
from .propulsion import rev_per_s_to_rpm, rpm_to_rev_per_s
from .simulate import step_line
from .uncertainty import line_rows

try:
    import gymnasium
    from gymnasium import spaces
    from gymnasium.utils import seeding
    from gymnasium.vector.utils import batch_space
except ImportError as exc:  # pragma: no cover - exercised with gymnasium hidden
    raise ImportError(
        "fuzzyship.envs needs gymnasium >= 1.1, which is not installed; install it with: "
        + install_hint("rl")
    ) from exc

AutoresetMode = getattr(gymnasium.vector, "AutoresetMode", None)
if AutoresetMode is None:  # pragma: no cover - gymnasium 1.0
    raise ImportError(
        f"fuzzyship.envs needs gymnasium >= 1.1 (for gymnasium.vector.AutoresetMode), found "
        f"{gymnasium.__version__}; upgrade with: {install_hint('rl', upgrade=True)}"
    )

__all__ = [
    "ENV_ID",
    "ACTIONS",
    "STATUSES",
    "RENDER_MODES",
    "SurgeSpeedEnv",
    "SurgeSpeedVectorEnv",
    "default_action_bounds",
    "step_speeds",
]

#: The registered id.
ENV_ID = "fuzzyship/SurgeSpeed-v0"

#: What the agent sets: net thrust [N] or shaft speed [rev/s].
ACTIONS = ("thrust", "shaft_speed")

_RPM_ACTION = ("action='rpm' [rev/min] is deprecated: pass action='shaft_speed' and give "
               "actions and action_bounds in rev/s, rpm/60 "
               "(fuzzyship.propulsion.rpm_to_rev_per_s)")

#: ``info["status"]`` values: every speed is in the range, or one has left it.
STATUSES = ("inside", "left range")

# Row k of the speed state is the speed blend.TRAJECTORIES[k], driven by the line
# blend.LINE_NAMES[k] (nominal, lower bound, upper bound)
_LINE_COLUMN = np.array([[line] for line in blend.LINE_NAMES])  # one row of step() per line

# Default horizon [steps] and the default reference band: the middle 80 % of the range.
_DEFAULT_STEPS = 1000
_REFERENCE_MARGIN = 0.1


def _autoreset_key(name) -> str:
    """``'next_step'``, ``'NextStep'``, ``'next-step'``: one key, whatever the case."""
    return name.lower().replace("_", "").replace("-", "")


_AUTORESET_NAMES = {_autoreset_key(m.value): m for m in AutoresetMode}


class _SpecHorizon(int):
    """The default horizon: 1000 steps, but none of the env's own when it was made by
    ``gymnasium.make`` of a registration with a horizon, whose ``TimeLimit`` wrapper
    then truncates (at the registered horizon, or at the ``max_episode_steps`` given to
    ``make``, which ``make`` never passes to the environment)."""

    def __repr__(self):
        return f"{int(self)} (gymnasium.make's TimeLimit when made by it)"


_FROM_SPEC = _SpecHorizon(_DEFAULT_STEPS)


# -- the plant step -------------------------------------------------------------------


def default_action_bounds(model: SurgeModel, action: str = "thrust") -> tuple[float, float]:
    """The default ``(low, high)`` of the action box.

    Parameters
    ----------
    model : SurgeModel
    action : {'thrust', 'shaft_speed'}
        What the agent sets; the deprecated ``'rpm'`` gives the shaft-speed box in
        rev/min.

    Returns
    -------
    (float, float)
        * ``'thrust'`` [N]: from the largest blended resistance at the bottom of the
          speed range to the smallest at the top (over all three lines), so that no
          action in the box takes a line out of the range: at the bottom every line's
          thrust is at least its resistance, at the top at most. (From the smallest to
          the largest, as before, a saturated action at rest ended an episode at once
          through the lower bound.)
        * ``'shaft_speed'`` [rev/s]: up to the propeller's ``max_shaft_speed``, or
          without one, to the shaft speed that holds the top of the range; from 0 when
          the range has no astern part (``speed_range[0] >= 0``), else from minus that.
    """
    if _check_action(action) == "rpm":
        return tuple(rev_per_s_to_rpm(b) for b in _default_bounds(model, "shaft_speed"))
    return _default_bounds(model, action)


def _default_bounds(model, action):
    lo, hi = model.speed_range
    if action == "thrust":
        forces = _end_resistance(model, line_rows(model, model.uncertainty)
                                 if _family(model) else None)
        low, high = float(forces[:, 0].max()), float(forces[:, 1].min())
        if not low < high:
            raise ParameterError(
                f"no thrust keeps every line in the range: the lines need at least {low!r} N "
                f"at the bottom and at most {high!r} N at the top (the model's uncertainty "
                "is that wide); give action_bounds")
        return low, high
    prop = _propeller(model, action)
    if prop.max_shaft_speed is not None:
        top = prop.max_shaft_speed
    else:
        top = float(prop.shaft_speed_for(hi, float(model.thrust_for_speed(hi))))
    return (0.0 if lo >= 0.0 else -top), top


def step_speeds(model: SurgeModel, speeds, command, dt: float, action: str = "thrust", *,
                _rows=None, _ends=None):
    """Advance the nominal speed and both guaranteed bounds by ``dt`` under ``command``.

    Parameters
    ----------
    model : SurgeModel
    speeds : array_like, shape (3, n)
        Nominal speed, lower and upper speed bound [m/s] of ``n`` scenarios, each
        inside its line's range (``model.speed_range``, shifted by a current interval).
    command : array_like, shape (n,)
        Net thrust [N] (``action='thrust'``) or shaft speed [rev/s]
        (``action='shaft_speed'``; rev/min with the deprecated ``'rpm'``), held
        constant over the step.
    dt : float
        Step length [s], > 0.
    action : {'thrust', 'shaft_speed'}
        What ``command`` is.

    Returns
    -------
    new : numpy.ndarray, shape (3, n)
        The speeds after ``dt`` [m/s], clipped to each line's range (the speed range,
        shifted by the line's current under a current interval).
    left : numpy.ndarray of bool, shape (3, n)
        Which speeds left the range during the step (and were clipped).
    thrust : numpy.ndarray, shape (n,)
        The net thrust at the start of the step on the nominal speed [N].

    Notes
    -----
    Row ``k`` follows line ``('nominal', 'lower_bound', 'upper_bound')[k]`` from its own
    previous value: for thrust one ``model.step`` call steps all three rows of all
    scenarios (a line per row). A model with interval parameters
    (:attr:`SurgeModel.uncertainty <fuzzyship.model.SurgeModel.uncertainty>`) is stepped
    like a shaft speed, through the engine, each bound at its worst case and the nominal
    at the mid-parameter ship. For a shaft speed each line is integrated with the propeller thrust
    ``model.propeller.net_thrust(u, n)`` at its own current speed, inside the engine
    (:func:`fuzzyship.simulate.run_lines`), so that the comparison principle holds
    for the shaft speed held over the step. Thrust steps use ``on_exit='clip'``, and
    an exit is a speed held at an end of the range with the net force pointing out of
    it (under a constant thrust the speed is monotone over the step).
    """
    if _check_action(action) == "rpm":
        command = rpm_to_rev_per_s(command)
    speeds = check_real("speeds", speeds)
    if speeds.ndim != 2 or speeds.shape[0] != 3:
        raise ParameterError(
            f"speeds must have shape (3, n): the nominal speed, lower and upper bound of n "
            f"scenarios [m/s], got shape {speeds.shape} (one scenario is np.reshape(x, "
            "(3, 1)))")
    command = check_real("command", command)
    lo, hi = model.speed_range
    new = np.empty_like(speeds)
    left = np.zeros(speeds.shape, dtype=bool)
    family = _family(model)
    if action == "thrust" and not family:
        ends = _end_resistance(model) if _ends is None else _ends
        # all three lines in one (parallel) engine call, each row from its own speeds
        new = model.step(speeds, command[None, :], dt, line=_LINE_COLUMN, on_exit="clip")
        left = (((new <= lo) & (command[None, :] < ends[:, :1]))
                | ((new >= hi) & (command[None, :] > ends[:, 1:])))
        return new, left, command.copy()
    prop = None if action == "thrust" else _propeller(model, action)
    n = command
    t = np.array([0.0, dt])
    # one constant per scenario, as a column: never read as samples over t
    column = np.reshape(n, (-1, 1)) if np.ndim(n) == 1 else n
    drive = (as_drive(model, column, None, t, speeds.shape[1]) if prop is None
             else as_drive(model, None, column, t, speeds.shape[1]))
    # the model's interval parameters too: each bound at its worst case, the nominal the
    # mid-parameter ship, as in simulate
    rows = line_rows(model, model.uncertainty) if _rows is None else _rows
    for k in range(3):
        # a bound comes back widened by its margin, as model.step widens it
        u, left[k], _ = step_line(model, drive, dt, speeds[k], k, rows)
        shift = rows[:, k, engine.U_SHIFT]  # a current interval's, per line
        new[k] = np.clip(u, lo + shift, hi + shift)
    if prop is None:
        return new, left, command.copy()
    return new, left, np.asarray(prop.net_thrust(speeds[0], n), dtype=float)


def _family(model) -> bool:
    """True when the model carries interval parameters (:attr:`SurgeModel.uncertainty`)
    that the bounds must cover: then every action goes through the engine with them."""
    return model.uncertainty is not None and not model.uncertainty.empty


def _end_resistance(model, rows=None) -> np.ndarray:
    """``(3, 2)``: the thrust [N] that holds each speed row's line at the low and the high
    end of its range: the line's resistance there, and with the parameter ``rows`` of
    :func:`~fuzzyship.uncertainty.line_rows` its worst case (the factor on R, less the
    extra force; a current shifts the range, not the resistance at its ends)."""
    ends = np.array(model.speed_range)
    forces = np.stack([model.thrust_for_speed(ends, line) for line in blend.LINE_NAMES])
    if rows is None:
        return forces
    row = rows[0]  # (3 lines, fields): one row for the whole family
    factor = np.where(forces >= 0.0, row[:, engine.U_KPOS, None], row[:, engine.U_KNEG, None])
    return factor * forces - row[:, engine.U_FORCE, None]


# -- argument checks --------------------------------------------------------------------


def _check_action(action):
    """``action`` checked; the deprecated ``'rpm'`` is kept, with a warning."""
    if action == "rpm":
        warn_deprecated(_RPM_ACTION)
    elif action not in ACTIONS:
        raise ParameterError(f"action must be {join(ACTIONS)}, got {action!r}")
    return action


def _propeller(model, action):
    if model.propeller is None:
        raise ParameterError(
            f"action={action!r} needs a propeller, but model {model.name!r} has none; use "
            "action='thrust' or give the model a propeller"
        )
    return model.propeller



def _in_range(model, name, value, what="") -> float:
    v = float(check_finite(name, value))
    lo, hi = model.speed_range
    if not lo <= v <= hi:
        raise ParameterError(
            f"{name}{what} = {v!r} m/s is outside the model's speed_range [{lo!r}, {hi!r}] m/s; "
            f"it must lie in it"
        )
    return v


def _speed_spec(model, name, value, n=None):
    """A speed given as a constant, a ``(low, high)`` range or (vector) an array.

    Returns ``(kind, data)``: ``('const', float)``, ``('range', (low, high))``,
    ``('array', ndarray)`` or ``('callable', f)``.
    """
    if callable(value):
        if name == "u0":
            raise ParameterError("u0 must be a speed [m/s] or a (low, high) range, not callable")
        return "callable", value
    if isinstance(value, np.ndarray) and value.ndim == 1 and n is not None:
        if value.shape != (n,):
            raise ParameterError(
                f"{name} as an array gives one speed per scenario and must have shape ({n},), "
                f"got {value.shape}"
            )
        arr = check_finite(name, value)
        for i, v in enumerate(arr):
            _in_range(model, f"{name}[{i}]", v)
        return "array", arr.copy()
    if isinstance(value, (tuple, list)):
        if len(value) != 2:
            raise ParameterError(
                f"{name} as a sequence must be a range (low, high) [m/s], got {value!r}"
            )
        low = _in_range(model, f"{name}[0]", value[0])
        high = _in_range(model, f"{name}[1]", value[1])
        if low > high:
            raise ParameterError(f"{name} range must have low <= high, got {value!r}")
        return "range", (low, high)
    if isinstance(value, np.ndarray) and value.ndim != 0:
        raise ParameterError(
            f"{name} must be a speed [m/s], a (low, high) tuple"
            + (", a callable of time" if name == "reference" else "")
            + (f" or an array of shape ({n},)" if n is not None else "")
            + f", got an array of shape {value.shape}"
        )
    return "const", _in_range(model, name, value)


def _check_reference_value(model, value, t):
    """A callable reference's values, refused outside the range."""
    r = check_real("reference", value)
    lo, hi = model.speed_range
    bad = ~np.isfinite(r) | (r < lo) | (r > hi)
    if np.any(bad):
        v = float(r[bad].ravel()[0]) if r.ndim else float(r)
        tt = float(np.asarray(t)[bad].ravel()[0]) if np.ndim(t) else float(t)
        raise ParameterError(
            f"reference({tt!r}) = {v!r} m/s is outside the model's speed_range "
            f"[{lo!r}, {hi!r}] m/s; a reference must lie in it"
        )
    return r


#: The unit of each kind of action.
_ACTION_UNITS = {"thrust": "N", "shaft_speed": "rev/s", "rpm": "rev/min"}


class _Setup:
    """The checked arguments both environments share (no state of an episode)."""

    def __init__(self, model, dt, action, reference, reward, max_episode_steps, u0,
                 action_bounds, action_penalty, exit_penalty, n=None):
        from .config import as_model

        self.model = as_model(model)
        self.dt = _check_dt(dt)
        _check_action(action)
        self.action = action
        # what step_speeds is given: the deprecated rpm actions are converted per step
        self.kind = "thrust" if action == "thrust" else "shaft_speed"
        if action != "thrust":
            _propeller(self.model, action)
        lo, hi = self.model.speed_range
        self.speed_range = (lo, hi)
        if reference is None:
            w = _REFERENCE_MARGIN * (hi - lo)
            reference = (lo + w, hi - w)
        self.reference = _speed_spec(self.model, "reference", reference, n)
        if u0 is not None:
            self.u0 = _speed_spec(self.model, "u0", u0, n)
        if max_episode_steps is not None:
            if (isinstance(max_episode_steps, bool)
                    or not isinstance(max_episode_steps, (int, np.integer))
                    or max_episode_steps < 1):
                raise ParameterError(
                    f"max_episode_steps must be an integer >= 1 or None, got {max_episode_steps!r}"
                )
            max_episode_steps = int(max_episode_steps)
        self.max_episode_steps = max_episode_steps
        self.bounds = self._action_bounds(action_bounds)
        self.warned_units = False  # an action far outside the box, said once
        self.warned_horizon = False  # an episode past the default penalty's 1000 steps
        if reward is not None and not callable(reward):
            raise ParameterError(
                f"reward must be None (the squared tracking error) or a callable "
                f"reward(u, u_ref, action, info), got {reward!r}"
            )
        self.reward = reward
        if isinstance(action_penalty, bool) or not isinstance(
                action_penalty, (int, float, np.integer, np.floating)) or not (
                math.isfinite(action_penalty) and action_penalty >= 0):
            raise ParameterError(f"action_penalty must be finite and >= 0, got {action_penalty!r}")
        self.action_penalty = float(action_penalty)
        if exit_penalty is not None and (
                isinstance(exit_penalty, bool)
                or not isinstance(exit_penalty, (int, float, np.integer, np.floating))
                or not (math.isfinite(exit_penalty) and exit_penalty >= 0)):
            raise ParameterError(
                f"exit_penalty must be None (the default) or finite and >= 0, got {exit_penalty!r}"
            )
        self.exit_penalty = None if exit_penalty is None else float(exit_penalty)
        # what step_speeds would otherwise rebuild every step; with the model's interval
        # parameters every line runs at its worst case
        self.rows = (line_rows(self.model, self.model.uncertainty)
                     if self.kind == "shaft_speed" or _family(self.model) else None)
        if self.rows is not None and self.rows.shape[0] > 1:
            raise ParameterError(
                f"the environment takes one interval per parameter for all scenarios; the "
                f"model's uncertainty gives {self.rows.shape[0]} per-scenario rows (simulate "
                "takes those)")
        self.ends = _end_resistance(self.model)
        # a current interval shifts each line's range (speeds over the ground)
        shifts = (np.zeros(1) if self.rows is None
                  else self.rows[..., engine.U_SHIFT].ravel())
        lo_s = np.array([lo + min(0.0, float(shifts.min())), lo])
        hi_s = np.array([hi + max(0.0, float(shifts.max())), hi])
        # an episode starts where every line holds: a start beyond one line's shifted
        # range would end the episode at its first step with an exit
        # (never empty: Uncertainty.check refuses a current wider than the range)
        self.start_range = (lo + float(shifts.max()), hi + float(shifts.min()))
        if u0 is None:  # at rest, or the nearest speed every line holds, in the range
            first, last = max(lo, self.start_range[0]), min(hi, self.start_range[1])
            self.u0 = ("const", min(max(0.0, first), last))
        self.check_start("u0", self.u0)
        self.observation_space = spaces.Box(lo_s, hi_s, dtype=np.float64)
        a_lo, a_hi = self.bounds
        self.action_space = spaces.Box(np.array([a_lo]), np.array([a_hi]), dtype=np.float64)

    def _action_bounds(self, bounds):
        if bounds is None:
            low, high = _default_bounds(self.model, self.kind)
            if self.action == "rpm":
                low, high = rev_per_s_to_rpm(low), rev_per_s_to_rpm(high)
            return low, high
        unit = _ACTION_UNITS[self.action]
        try:
            low, high = check_real("action_bounds", bounds)
            low, high = float(low), float(high)
        except (TypeError, ValueError):
            raise ParameterError(
                f"action_bounds must be a pair (low, high) [{unit}], got {bounds!r}"
            ) from None
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise ParameterError(
                f"action_bounds must be finite with low < high [{unit}], got {bounds!r}"
            )
        nmax = None if self.kind == "thrust" else self.model.propeller.max_shaft_speed
        if nmax is not None:
            top, name = ((rev_per_s_to_rpm(nmax), "max_shaft_speed in rpm")
                         if self.action == "rpm" else (nmax, "max_shaft_speed"))
            if max(abs(low), abs(high)) > top * (1 + 1e-12):
                raise ParameterError(
                    f"action_bounds {bounds!r} {unit} exceed the propeller's {name} = "
                    f"{top!r} {unit}; they must lie within +-{top!r} {unit}"
                )
        return low, high

    def command(self, action):
        """The clipped action(s) as :func:`step_speeds` takes them (rpm in rev/s)."""
        return rpm_to_rev_per_s(action) if self.action == "rpm" else action

    # -- per episode and per step -------------------------------------------------

    def check_start(self, name, spec):
        """Refuse initial speeds outside :attr:`start_range` (a current interval's
        worst cases), naming them; ``spec`` is a :func:`_speed_spec` pair."""
        kind, data = spec
        values = [data] if kind == "const" else data if kind == "array" else list(data)
        low, high = self.start_range
        if low == self.speed_range[0] and high == self.speed_range[1]:
            return  # no current interval: the speed range itself was checked
        # lo + c_hi written by hand may differ from the sum here in its last bit
        slack = 1e-12 * max(1.0, abs(low), abs(high))
        for k, v in enumerate(values):
            if not low - slack <= v <= high + slack:
                where = "" if kind == "const" else f"[{k}]"
                raise ParameterError(
                    f"{name}{where} = {float(v)!r} m/s is outside [{low!r}, {high!r}] m/s, "
                    f"the speeds over the ground whose speed through the water stays in "
                    f"speed_range {list(self.speed_range)} m/s under every current of the "
                    f"model's uncertainty: an episode started there would end at its first "
                    f"step with a range exit")

    def clip(self, actions) -> np.ndarray:
        """Actions clipped to the box, as gymnasium's envs do; the first one 10 times
        beyond the box's size, a slip of units (rpm for rev/s), is warned of once."""
        a_lo, a_hi = self.bounds
        if not self.warned_units and np.any(np.abs(actions) > 10.0 * max(abs(a_lo), abs(a_hi))):
            self.warned_units = True
            unit = _ACTION_UNITS[self.action]
            worst = float(actions[np.argmax(np.abs(actions))])
            hint = ("rpm given as rev/s? divide by 60" if self.action == "shaft_speed"
                    else "is it in another unit?")
            if worst < a_lo and a_lo >= 0.0:  # no astern part: no unit makes it fit
                hint = "the box has no astern part"
            warnings.warn(
                f"action {worst!r} {unit} is more than 10 times the action box [{a_lo!r}, "
                f"{a_hi!r}] {unit}, and is clipped to it: {hint} (said once per "
                "environment)", UserWarning, stacklevel=3)
        return np.clip(actions, a_lo, a_hi)

    def draw(self, spec, rng):
        """A per-episode value of a speed spec (None for a callable reference)."""
        kind, data = spec
        if kind == "range":
            return float(rng.uniform(data[0], data[1]))
        if kind == "const":
            return data
        return None

    def reference_at(self, value, t):
        """The reference [m/s] at time(s) ``t`` [s] for the episode's drawn ``value``."""
        kind, data = self.reference
        if kind == "callable":
            return _check_reference_value(self.model, data(t), t)
        return value

    def rewards(self, u, u_ref, action, info, left, steps):
        """The step's reward(s): the default or the user's, minus the exit penalty."""
        if self.reward is not None:
            r = np.asarray(self.reward(u, u_ref, action, info), dtype=float)
            penalty = 0.0 if self.exit_penalty is None else self.exit_penalty
            return r - np.where(left, penalty, 0.0)
        a_lo, a_hi = self.bounds
        a = (2.0 * np.asarray(action) - (a_hi + a_lo)) / (a_hi - a_lo)  # in [-1, 1]
        r = -(u - u_ref) ** 2 - self.action_penalty * a**2
        if self.exit_penalty is None:
            lo, hi = self.speed_range
            # without a horizon of its own (None, or gymnasium's TimeLimit holding one),
            # the steps left are counted against 1000: with none counted, leaving cost
            # one step's worst tracking, and an agent learnt to leave
            horizon = (_DEFAULT_STEPS if self.max_episode_steps is None
                       else self.max_episode_steps)
            penalty = (hi - lo) ** 2 * (np.maximum(horizon - steps, 0) + 1.0)
            if (self.max_episode_steps is None and not self.warned_horizon
                    and np.any(np.asarray(steps) > horizon)):
                self.warned_horizon = True
                warnings.warn(
                    f"an episode has run past step {horizon} with the default exit "
                    "penalty and no horizon this environment knows (gymnasium.make's "
                    "TimeLimit keeps its max_episode_steps to itself, or None was "
                    "given): the penalty counts the steps left against "
                    f"{horizon}, so from here leaving the speed range costs one step's "
                    "worst tracking; give exit_penalty=(high - low)**2 * (horizon + 1) "
                    f"for a longer horizon, {(hi - lo) ** 2:.6g} * (horizon + 1) here "
                    "(said once per environment)", UserWarning, stacklevel=3)
        else:
            penalty = self.exit_penalty
        return r - np.where(left, penalty, 0.0)


def _check_dt(dt) -> float:
    if isinstance(dt, bool) or not isinstance(dt, (int, float, np.integer, np.floating)) or not (
            math.isfinite(dt) and dt > 0):
        raise ParameterError(f"dt must be a finite time step > 0 [s], got {dt!r}")
    return float(dt)


#: What ``render_mode`` may be: an image of the episode for each :meth:`render`.
RENDER_MODES = ("rgb_array",)


def _exit_name(left) -> str | None:
    """``'lower'``, ``'nominal, upper'``, ... for one scenario's exits, or None."""
    names = [s for s, hit in zip(blend.TRAJECTORIES, left, strict=True) if hit]
    return ", ".join(names) if names else None


_SHARED_DOC = """
    model : SurgeModel or str or os.PathLike
        The ship, or the path of a YAML config (:func:`fuzzyship.load_model`).
    dt : float
        Time between actions [s], > 0 (default 1). Each action is held for ``dt``.
    action : {'thrust', 'shaft_speed'}
        What the agent sets: the net thrust [N] on the hull, or the shaft speed
        [rev/s] (needs ``model.propeller``; like the ``shaft_speed`` input of
        :func:`fuzzyship.control.to_nlsys`). The deprecated ``'rpm'`` takes actions
        and ``action_bounds`` in rev/min.
    reference : float, (low, high) or callable, optional
        The reference speed [m/s]: a constant; a range from which each episode draws
        one uniformly (seeded by ``reset(seed=...)``); or a callable of time [s]
        (since the episode's start) returning a speed. Every value must lie in the
        speed range. Default: drawn from the middle 80 % of the range.
    reward : callable, optional
        ``reward(u, u_ref, action, info) -> float`` of the nominal speed and the
        reference after the step [m/s], the clipped action and the step's ``info``.
        Default: ``-(u - u_ref)**2 - action_penalty * a**2`` [m^2/s^2], with ``a`` the
        action scaled to [-1, 1] over the action box.
    max_episode_steps : int or None
        Horizon [steps] after which an episode is truncated (default 1000); None for
        none. Through ``gymnasium.make`` the horizon is gymnasium's ``TimeLimit``
        wrapper (the registered 1000 steps, or the ``max_episode_steps`` given to
        ``make``, which ``make`` keeps to itself), and the environment, left at this
        default, adds no cap of its own. The default exit penalty then, and with None,
        counts the steps left against 1000: give ``exit_penalty`` for a longer
        horizon, or none, where leaving after step 1000 would pay (an episode that
        runs past step 1000 so warns, once per environment).
    u0 : float or (low, high), optional
        Initial speed [m/s] of every line, or a range drawn per episode, in
        ``speed_range = (lo, hi)``. Under a current interval ``(c_lo, c_hi)`` of the
        model's uncertainty it must also lie in ``[lo + c_hi, hi + c_lo]``, where every
        current keeps the speed through the water in the range. Default: 0, or the end
        of those intervals nearest to 0 if 0 is outside them.
    action_bounds : (float, float), optional
        The action box [N or rev/s]; default :func:`default_action_bounds`. Actions
        are clipped to it. Shaft-speed bounds must lie within the propeller's
        ``max_shaft_speed``.
    action_penalty : float
        Weight of the squared scaled action in the default reward [m^2/s^2], >= 0
        (default 0).
    exit_penalty : float, optional
        Subtracted from the reward of a step that leaves the speed range, in the
        reward's unit ([m^2/s^2] for the default reward). Default: for
        the default reward ``(high - low)**2 * (steps left + 1)`` of the range, so that
        leaving never pays more than the worst tracking until the horizon; for a
        user's ``reward`` 0 (it sees ``info["status"]``)."""

_INFO_DOC = """
    ``info`` holds ``speed`` (nominal), ``speed_lower`` and ``speed_upper`` (the
    guaranteed bounds) [m/s], ``reference`` [m/s], ``time`` [s], ``thrust`` (the net
    thrust at the start of the step on the nominal speed) [N], ``action`` (clipped) and
    ``status``: ``'inside'``, or ``'left range'`` when a speed has left ``speed_range``;
    then ``exit`` names which (``'nominal'``, ``'lower'``, ``'upper'``, comma-joined;
    None while inside), the episode terminates and the speeds are held at the range's
    end."""


# -- the single environment -------------------------------------------------------------


class SurgeSpeedEnv(gymnasium.Env):  # noqa: D101 - the docstring is built below
    __doc__ = f"""Track a reference speed with the surge model; bounds come in ``info``.

    Observation ``[speed, reference]`` [m/s] in a ``Box`` of the speed range; action a
    ``Box`` of shape (1,): the net thrust [N] or the shaft speed [rev/s].

    Parameters
    ----------{_SHARED_DOC}
    render_mode : {{None, 'rgb_array'}}
        With ``'rgb_array'``, :meth:`render` draws the episode so far (gymnasium's
        ``RecordVideo`` wrapper takes these frames); the env then keeps the episode's
        speeds. Default None: nothing is kept or drawn.

    Notes
    -----
    Each step holds the clipped action for ``dt`` and advances the nominal speed and
    both guaranteed bounds with :func:`step_speeds`, every one from its own previous
    value, so the bounds enclose the true ship driven by the same actions.{_INFO_DOC}

    Raises
    ------
    ParameterError
        For an unknown ``action``, ``dt <= 0``, ``action='shaft_speed'`` without a propeller, a
        reference or ``u0`` outside the speed range, and other bad arguments; the
        message names the argument, its value and what is allowed.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 30}

    def __init__(self, model, *, dt: float = 1.0, action: str = "thrust", reference=None,
                 reward: Callable | None = None, max_episode_steps: int | None = _FROM_SPEC,
                 u0=None, action_bounds: Sequence[float] | None = None,
                 action_penalty: float = 0.0, exit_penalty: float | None = None,
                 render_mode: str | None = None):
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ParameterError(
                f"render_mode must be None or one of {join(RENDER_MODES)}, got {render_mode!r}")
        self.render_mode = render_mode
        self._history = None  # (t, nominal, lower, upper, reference, thrust) rows, rendering
        self._renderer = None  # plot.EpisodeRenderer, made at the first render
        self._horizon_from_spec = type(max_episode_steps) is _SpecHorizon
        self._setup = _Setup(model, dt, action, reference, reward, max_episode_steps, u0,
                             action_bounds, action_penalty, exit_penalty)
        self.model = self._setup.model
        self.dt = self._setup.dt
        self.action = action
        self.max_episode_steps = self._setup.max_episode_steps
        self.observation_space = self._setup.observation_space
        self.action_space = self._setup.action_space
        self._speeds = None  # (3,) nominal, lower, upper [m/s]; None before reset
        self._done = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode.

        Parameters
        ----------
        seed : int, optional
            Seeds the episode's draws of ``u0`` and the reference (as
            :meth:`gymnasium.Env.reset`).
        options : dict, optional
            May set ``u0`` [m/s] and ``reference`` [m/s], as constants, for this
            episode.
        """
        super().reset(seed=seed)
        s = self._setup
        if self._horizon_from_spec and self.spec is not None:
            registered = gymnasium.registry.get(self.spec.id)
            if registered is not None and registered.max_episode_steps is not None:
                # made by gymnasium.make of a registration with a horizon: its TimeLimit
                # holds it (that one, or the caller's max_episode_steps, which make
                # keeps to itself), so a cap of our own would cut a longer one short,
                # and the default exit penalty counts against 1000 without it
                self.max_episode_steps = s.max_episode_steps = None
        ref = s.draw(s.reference, self.np_random)
        u0 = s.draw(s.u0, self.np_random)
        if options:
            unknown = set(options) - {"u0", "reference"}
            if unknown:
                raise ParameterError(
                    f"reset options may hold 'u0' and 'reference', got {sorted(unknown)}")
            if "u0" in options:
                u0 = _in_range(self.model, "options['u0']", options["u0"])
                s.check_start("options['u0']", ("const", u0))
            if "reference" in options:
                ref = _in_range(self.model, "options['reference']", options["reference"])
        self._episode_ref = ref
        self._speeds = np.full(3, u0)
        self._t = 0.0
        self._steps = 0
        self._done = False
        ref_now = float(s.reference_at(ref, 0.0)) if ref is None else ref
        self._ref = ref_now
        info = self._info(np.zeros(3, dtype=bool), float("nan"), float("nan"))
        if self.render_mode is not None:
            self._history = [self._history_row(float("nan"))]
        return self._obs(), info

    def step(self, action):
        """Hold ``action`` (clipped to the box) for ``dt`` and advance all three speeds.

        Parameters
        ----------
        action : array_like, shape (1,)
            Net thrust [N] or shaft speed [rev/s].

        Returns
        -------
        observation : numpy.ndarray
            ``[speed, reference]`` [m/s] after the step.
        reward : float
        terminated : bool
            A speed (nominal or a bound) left the speed range.
        truncated : bool
            ``max_episode_steps`` reached.
        info : dict
            See the class notes.

        Raises
        ------
        gymnasium.error.ResetNeeded
            Before :meth:`reset`, or after a step that left the range.
        """
        if self._speeds is None or self._done:
            raise gymnasium.error.ResetNeeded(
                "call reset() first" if self._speeds is None else
                "the episode has terminated (a speed left the range); call reset()"
            )
        s = self._setup
        a = check_real("action", action).reshape(-1)
        if a.size != 1 or not np.isfinite(a[0]):
            raise ParameterError(f"action must be one finite number, got {action!r}")
        a = float(s.clip(a)[0])
        new, left, thrust = step_speeds(self.model, self._speeds[:, None],
                                        np.array([s.command(a)]), self.dt, s.kind,
                                        _rows=s.rows, _ends=s.ends)
        self._speeds = new[:, 0]
        left = left[:, 0]
        self._steps += 1
        self._t = self._steps * self.dt
        if self._episode_ref is None:
            self._ref = float(s.reference_at(None, self._t))
        info = self._info(left, float(thrust[0]), a)
        if self.render_mode is not None:
            self._history[-1][-1] = info["thrust"]  # the thrust of the step that ends here
            self._history.append(self._history_row(float("nan")))
        u = float(self._speeds[0])
        reward = float(s.rewards(u, self._ref, a, info, bool(left.any()), self._steps))
        terminated = bool(left.any())
        self._done = terminated
        truncated = (not terminated and self.max_episode_steps is not None
                     and self._steps >= self.max_episode_steps)
        return self._obs(), reward, terminated, bool(truncated), info

    def render(self):
        """The episode so far as an RGB image (``render_mode="rgb_array"``).

        Returns
        -------
        ndarray of uint8, shape (480, 640, 3), or None
            :func:`fuzzyship.plot.episode_frame`: the nominal speed with its guaranteed
            band and the reference [m/s], the band about the nominal, and each step's
            thrust [N, drawn in kN]. None, with gymnasium's warning, without a render mode.

        Raises
        ------
        gymnasium.error.ResetNeeded
            Before :meth:`reset`.
        """
        if self.render_mode is None:
            gymnasium.logger.warn(
                "render() without a render mode: make the env with render_mode='rgb_array'")
            return None
        if self._history is None:
            raise gymnasium.error.ResetNeeded("call reset() before render()")
        if self._renderer is None:
            from .plot import EpisodeRenderer  # matplotlib only when rendering

            self._renderer = EpisodeRenderer()
        rows = np.array(self._history)
        return self._renderer(rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3], rows[:, 4],
                              thrust=rows[:-1, 5], speed_range=self.model.speed_range)

    def _history_row(self, thrust):
        return [self._t, *map(float, self._speeds), float(self._ref), thrust]

    def _obs(self):
        return np.array([self._speeds[0], self._ref])

    def _info(self, left, thrust, action):
        return {
            "speed": float(self._speeds[0]),
            "speed_lower": float(self._speeds[1]),
            "speed_upper": float(self._speeds[2]),
            "reference": float(self._ref),
            "time": float(self._t),
            "thrust": thrust,
            "action": action,
            "status": STATUSES[1] if left.any() else STATUSES[0],
            "exit": _exit_name(left),
        }


# -- the vector environment -------------------------------------------------------------


class SurgeSpeedVectorEnv(gymnasium.vector.VectorEnv):  # noqa: D101 - built below
    __doc__ = f"""``num_envs`` speed-tracking scenarios of one ship, stepped together.

    The batched form of :class:`SurgeSpeedEnv`: ``single_observation_space`` and
    ``single_action_space`` are that environment's, and one :meth:`step` makes one
    array-valued plant step of all three lines for all scenarios
    (:func:`step_speeds`). Scenario ``i`` after ``reset(seed=s)`` behaves exactly like
    ``SurgeSpeedEnv(...).reset(seed=s + i)`` followed by the same actions.

    Parameters
    ----------
    num_envs : int
        Number of scenarios, >= 1.{_SHARED_DOC}
        In addition ``reference`` and ``u0`` may be numpy arrays of shape
        ``(num_envs,)``, one constant per scenario; a callable reference is called with
        an array of the scenarios' times [s]. A user's ``reward`` is called with
        arrays of shape ``(num_envs,)`` and the batched ``info`` and returns an array.
    autoreset_mode : gymnasium.vector.AutoresetMode or str
        ``NEXT_STEP`` (default, gymnasium's): a scenario that ended is reset by the
        next :meth:`step`, which ignores its action and returns its first observation
        with reward 0. ``SAME_STEP``: it is reset within the step that ended it, whose
        ``info["final_obs"]`` and ``info["final_info"]`` keep the last ones.
        ``DISABLED``: reset ended scenarios yourself with
        ``reset(options={{"reset_mask": mask}})``.
    render_mode : None
        The vector environment does not render; anything but None is refused (render a
        :class:`SurgeSpeedEnv`).

    Notes
    -----
    The batched ``info`` has one array per key of :class:`SurgeSpeedEnv`'s ``info``,
    each with its ``_key`` mask (all True; the step's thrust and action are NaN for a
    scenario that was just reset).{_INFO_DOC}
    """

    def __init__(self, model, num_envs: int = 1, *, dt: float = 1.0, action: str = "thrust",
                 reference=None, reward: Callable | None = None,
                 max_episode_steps: int | None = _DEFAULT_STEPS, u0=None,
                 action_bounds: Sequence[float] | None = None, action_penalty: float = 0.0,
                 exit_penalty: float | None = None,
                 autoreset_mode=AutoresetMode.NEXT_STEP, render_mode: str | None = None):
        if render_mode is not None:  # what gymnasium.make_vec may pass on
            raise ParameterError(
                f"the vector environment does not render (render_mode must be None, got "
                f"{render_mode!r}); render one SurgeSpeedEnv instead")
        self.render_mode = None
        if (isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer))
                or num_envs < 1):
            raise ParameterError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        self.num_envs = int(num_envs)
        self._setup = s = _Setup(model, dt, action, reference, reward, max_episode_steps, u0,
                                 action_bounds, action_penalty, exit_penalty, n=self.num_envs)
        try:
            mode = (autoreset_mode if isinstance(autoreset_mode, AutoresetMode)
                    else _AUTORESET_NAMES[_autoreset_key(autoreset_mode)])
        except (KeyError, AttributeError):
            raise ParameterError(
                f"autoreset_mode must be a gymnasium.vector.AutoresetMode or one of "
                f"{join(m.value for m in AutoresetMode)}, got {autoreset_mode!r}"
            ) from None
        self.autoreset_mode = mode
        self.metadata = {"render_modes": [], "autoreset_mode": mode}
        self.model = s.model
        self.dt = s.dt
        self.action = action
        self.max_episode_steps = s.max_episode_steps
        self.single_observation_space = s.observation_space
        self.single_action_space = s.action_space
        self.observation_space = batch_space(s.observation_space, self.num_envs)
        self.action_space = batch_space(s.action_space, self.num_envs)
        self._rngs = None
        self._speeds = None  # (3, n) nominal, lower, upper [m/s]

    # -- episodes -------------------------------------------------------------------

    def _draw(self, spec, idx):
        kind, data = spec
        if kind == "const":
            return np.full(idx.size, data)
        if kind == "array":
            return data[idx]
        if kind == "range":
            return np.array([self._rngs[i].uniform(data[0], data[1]) for i in idx])
        return np.full(idx.size, np.nan)  # callable: evaluated at each time

    def _reset_rows(self, idx):
        """Start new episodes for the scenarios ``idx`` (reference drawn before u0)."""
        s = self._setup
        self._episode_ref[idx] = self._draw(s.reference, idx)
        self._speeds[:, idx] = self._draw(s.u0, idx)[None, :]
        self._t[idx] = 0.0
        self._steps[idx] = 0
        self._left[idx] = False
        self._fixed_ref[idx] = False  # an autoreset's episode draws its own

    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict | None = None):
        """Reset every scenario, or those of ``options["reset_mask"]``.

        Parameters
        ----------
        seed : int or sequence of int, optional
            Reseeds the scenarios that are reset: an int ``s`` gives scenario ``i`` the
            seed ``s + i``; or one seed per scenario.
        options : dict, optional
            May hold ``"reset_mask"``, a boolean array of shape ``(num_envs,)`` that
            selects the scenarios to reset (all of them on the first reset); and
            ``"u0"`` and ``"reference"`` [m/s], a number or an array of shape
            ``(num_envs,)`` (of which the reset scenarios' entries are used), constant
            for those episodes, as the single env's options.
        """
        n = self.num_envs
        mask = np.ones(n, dtype=bool)
        given = {}
        if options:
            unknown = set(options) - {"reset_mask", "u0", "reference"}
            if unknown:
                raise ParameterError(f"reset options may hold 'reset_mask', 'u0' and "
                                     f"'reference', got {sorted(unknown)}")
            if "reset_mask" in options:
                mask = np.asarray(options["reset_mask"], dtype=bool)
                if mask.shape != (n,):
                    raise ParameterError(
                        f"reset_mask must be a boolean array of shape ({n},), got {mask.shape}")
            for key in ("u0", "reference"):
                if key in options:
                    given[key] = self._per_scenario_speeds(f"options[{key!r}]", options[key],
                                                           mask)
            if "u0" in given:
                self._setup.check_start("options['u0']", ("array", np.where(
                    mask, given["u0"], self._setup.start_range[0])))
        if self._speeds is None:
            if not mask.all():
                raise ParameterError("the first reset must reset every scenario (no reset_mask)")
            self._speeds = np.zeros((3, n))
            self._episode_ref = np.zeros(n)
            self._fixed_ref = np.zeros(n, dtype=bool)  # a reset option's reference
            self._ref = np.zeros(n)
            self._t = np.zeros(n)
            self._steps = np.zeros(n, dtype=np.int64)
            self._left = np.zeros(n, dtype=bool)
            self._autoreset = np.zeros(n, dtype=bool)
            self._rngs = [None] * n
        if seed is not None:
            seeds = [seed + i for i in range(n)] if isinstance(seed, (int, np.integer)) \
                else list(seed)
            if len(seeds) != n:
                raise ParameterError(f"seed must be an int or {n} ints, got {len(seeds)}")
            super().reset(seed=int(seeds[0]))
        else:
            seeds = [None] * n
        idx = np.flatnonzero(mask)
        for i in idx:
            if seed is not None or self._rngs[i] is None:
                self._rngs[i] = seeding.np_random(seeds[i])[0]
        self._reset_rows(idx)
        if "u0" in given:
            self._speeds[:, idx] = given["u0"][idx][None, :]
        self._fixed_ref[idx] = "reference" in given
        if "reference" in given:
            self._episode_ref[idx] = given["reference"][idx]
        self._update_reference(idx)
        self._autoreset[idx] = False
        nan = np.full(n, np.nan)
        return self._obs(), self._infos(np.zeros((3, n), dtype=bool), nan, nan)

    def _update_reference(self, idx):
        s = self._setup
        if s.reference[0] == "callable":
            moving = idx[~self._fixed_ref[idx]]
            if moving.size:
                self._ref[moving] = s.reference_at(None, self._t[moving])
            fixed = idx[self._fixed_ref[idx]]
            self._ref[fixed] = self._episode_ref[fixed]
        else:
            self._ref[idx] = self._episode_ref[idx]

    def _per_scenario_speeds(self, name, value, mask) -> np.ndarray:
        """A reset option's speeds [m/s]: one per scenario, those ``mask`` resets each
        finite and in the speed range (the others are not used)."""
        arr = np.asarray(check_real(name, value), dtype=float)
        n = self.num_envs
        if arr.ndim == 0:
            arr = np.full(n, float(arr))
        if arr.shape != (n,):
            raise ParameterError(
                f"{name} must be a number or an array of shape ({n},), got shape {arr.shape}")
        lo, hi = self.model.speed_range
        outside = np.flatnonzero(mask & ~((arr >= lo) & (arr <= hi)))  # NaN too
        if outside.size:
            k = int(outside[0])
            _in_range(self.model, f"{name}[{k}]", arr[k])  # raises, naming it
        return arr

    # -- stepping -------------------------------------------------------------------

    def step(self, actions):
        """Step every scenario with its action.

        Parameters
        ----------
        actions : array_like, shape (num_envs, 1) or (num_envs,)
            One action per scenario: net thrust [N] or shaft speed [rev/s], clipped
            to the action box.

        Returns
        -------
        tuple
            Batched ``(observations, rewards, terminations, truncations, infos)``
            with the semantics of :class:`SurgeSpeedEnv` per scenario and the
            autoreset of :attr:`autoreset_mode`.
        """
        if self._speeds is None:
            raise gymnasium.error.ResetNeeded("call reset() first")
        s = self._setup
        n = self.num_envs
        a = check_real("actions", actions)
        if a.shape not in ((n, 1), (n,)):
            raise ParameterError(
                f"actions must have shape ({n}, 1) (or ({n},)), got {a.shape}")
        a = a.reshape(n)
        if not np.all(np.isfinite(a)):
            raise ParameterError("actions must be finite")
        a = s.clip(a)
        mode = self.autoreset_mode
        if mode == AutoresetMode.DISABLED and np.any(self._left):
            i = int(np.argmax(self._left))
            raise gymnasium.error.ResetNeeded(
                f"scenario {i} has terminated (a speed left the range); reset it with "
                "reset(options={'reset_mask': mask})")
        fresh = self._autoreset.copy() if mode == AutoresetMode.NEXT_STEP else np.zeros(n, bool)
        active = np.flatnonzero(~fresh)
        left = np.zeros((3, n), dtype=bool)
        thrust = np.full(n, np.nan)
        if active.size:
            sub = self._speeds if active.size == n else self._speeds[:, active]
            new, lft, thr = step_speeds(self.model, sub, s.command(a[active]), self.dt,
                                        s.kind, _rows=s.rows, _ends=s.ends)
            self._speeds[:, active] = new
            left[:, active] = lft
            thrust[active] = thr
            self._steps[active] += 1
            self._t[active] = self._steps[active] * self.dt
        if fresh.any():
            self._reset_rows(np.flatnonzero(fresh))
        self._update_reference(np.arange(n))
        acted = np.where(fresh, np.nan, a)
        infos = self._infos(left, thrust, acted)
        u = self._speeds[0]
        any_left = left.any(axis=0)
        rewards = np.asarray(s.rewards(u, self._ref, a, infos, any_left, self._steps),
                             dtype=float) * np.ones(n)
        rewards[fresh] = 0.0
        terminated = any_left & ~fresh
        self._left = terminated.copy()
        if self.max_episode_steps is None:
            truncated = np.zeros(n, dtype=bool)
        else:
            truncated = ~terminated & ~fresh & (self._steps >= self.max_episode_steps)
        done = terminated | truncated
        obs = self._obs()
        if mode == AutoresetMode.NEXT_STEP:
            self._autoreset = done
        elif mode == AutoresetMode.SAME_STEP and done.any():
            idx = np.flatnonzero(done)
            final_obs = np.full(n, None, dtype=object)
            for i in idx:
                final_obs[i] = obs[i].copy()
            infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
            infos["final_info"] = {k: (v.copy() if isinstance(v, np.ndarray) else v)
                                   for k, v in infos.items() if not k.startswith("final")}
            infos["_final_info"] = done.copy()
            self._reset_rows(idx)
            self._update_reference(idx)
            self._left[idx] = False
            obs = self._obs()
            fresh_infos = self._infos(np.zeros((3, n), dtype=bool), thrust, acted)
            for k in ("speed", "speed_lower", "speed_upper", "reference", "time", "status",
                      "exit"):
                infos[k][idx] = fresh_infos[k][idx]
        return obs, rewards, terminated, truncated, infos

    def _obs(self):
        return np.stack([self._speeds[0], self._ref], axis=1)

    def _infos(self, left, thrust, action):
        n = self.num_envs
        any_left = left.any(axis=0)
        status = np.where(any_left, STATUSES[1], STATUSES[0]).astype(object)
        exits = np.full(n, None, dtype=object)
        for i in np.flatnonzero(any_left):
            exits[i] = _exit_name(left[:, i])
        infos = {
            "speed": self._speeds[0].copy(),
            "speed_lower": self._speeds[1].copy(),
            "speed_upper": self._speeds[2].copy(),
            "reference": self._ref.copy(),
            "time": self._t.copy(),
            "thrust": np.asarray(thrust, dtype=float).copy(),
            "action": np.asarray(action, dtype=float).copy(),
            "status": status,
            "exit": exits,
        }
        ones = np.ones(n, dtype=bool)
        for k in list(infos):
            infos[f"_{k}"] = ones
        return infos


# -- registration --------------------------------------------------------------------------

if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        entry_point="fuzzyship.envs:SurgeSpeedEnv",
        vector_entry_point="fuzzyship.envs:SurgeSpeedVectorEnv",
        max_episode_steps=_DEFAULT_STEPS,  # gymnasium's TimeLimit holds it (reset)
    )
