"""Interval parameters: bounds that hold for every ship of a family, not one.

The true ship is ``m du/dt = T(t, u) - k R(u - u_c(t)) + d(t)``. Every parameter here is
known only to lie in an interval:

- the resistance factor ``k`` (fouling, draught, weather);
- the total mass ``m``, added mass included;
- any time-varying extra force ``d(t)`` (wind, waves);
- any time-varying current ``u_c(t)``, the water's speed along the ship, on which R and
  the propeller's inflow act;
- with a propeller, its wake fraction ``w`` and thrust deduction ``t``.

:class:`Uncertainty` holds the intervals. :func:`line_rows` turns them into each line's
worst case for :mod:`fuzzyship.engine`; :meth:`Uncertainty.shifted` and
:func:`known_forcing_rows` add a *known* disturbance and current, which are point
intervals, to a family or to rows. The lower speed bound uses the smallest
right-hand side any member can have at each ``(t, u)``, the upper bound the largest, and
the nominal the mid-parameter model. ``docs/uncertainty.md`` derives this choice from
the monotonicity of the right-hand side in each parameter and from the comparison
principle. It also states when the choice holds; combinations for which it does not
are refused here.

The bounds enclose the *true* ship of every member. The nominal line is not a member: it
is the Takagi-Sugeno nominal line of the mid-parameter ship, not R itself. It lies between the
bounds whenever its right-hand side lies between theirs at every ``(t, u)``, which holds
unless a current interval has a positive width (:attr:`Uncertainty.encloses_nominal`).
With a spread current the nominal's line is evaluated at ``u - c_mid`` and the bounds'
lines at ``u - c_hi`` and ``u - c_lo``; where a blended line decreases (a steep membership
ramp from a tight rule to a loose one) the nominal may then leave the bounds, while every
member stays inside.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, fields

import numpy as np

from . import engine
from .errors import ParameterError, check_real, did_you_mean, join

__all__ = ["Uncertainty", "line_rows", "parameter_rows", "known_forcing_rows", "check_keys",
           "current_interval_reason", "KEYS", "QUANTITIES", "PROPELLER_KEYS", "MASS_SLIP",
           "RESISTANCE_FACTOR_SLIP"]

#: The keys of an ``uncertainty:`` section, and of :class:`Uncertainty`, with units.
KEYS = {
    "resistance_factor": "[-], > 0: R(u) is scaled by a factor in this interval",
    "mass": "[kg], > 0: total mass, added mass included",
    "disturbance_force": "[N]: any bounded, time-varying extra force",
    "current": "[m/s]: water speed along the ship; R acts on u - u_c",
    "wake_fraction": "[-], in [0, 1): with a propeller",
    "thrust_deduction": "[-], in [0, 1): with a propeller",
}

#: The intervals that act on a propeller's thrust from a shaft speed only (a net thrust
#: given as the input is not changed by them).
PROPELLER_KEYS = ("wake_fraction", "thrust_deduction")

#: What each interval of :data:`KEYS` measures, by the names of
#: :data:`fuzzyship.config.UNITS` (a file's units apply to it), or None for a factor.
QUANTITIES = {
    "resistance_factor": None, "mass": "mass", "disturbance_force": "force",
    "current": "speed", "wake_fraction": None, "thrust_deduction": None,
}


def _interval(name, value):
    """``(low, high)`` as float arrays (scalars, or one per scenario), checked."""
    if value is None:
        return None
    try:
        lo, hi = value
    except (TypeError, ValueError):
        raise ParameterError(
            f"uncertainty {name} must be an interval [low, high] ({KEYS[name]}), got "
            f"{value!r}"
        ) from None
    # bools, text and masked entries refused (numpy would read them as numbers)
    lo = check_real(f"uncertainty {name} (low)", lo)
    hi = check_real(f"uncertainty {name} (high)", hi)
    if lo.ndim > 1 or hi.ndim > 1:
        raise ParameterError(
            f"uncertainty {name}: each end is a number or one per scenario, got shapes "
            f"{lo.shape} and {hi.shape}"
        )
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise ParameterError(f"uncertainty {name} must be finite, got {value!r}")
    if np.any(lo > hi):
        raise ParameterError(
            f"uncertainty {name} = {_show(value)} is inverted: low must be <= high"
        )
    return lo, hi


def _show(value) -> str:
    try:
        lo, hi = value
        if np.ndim(lo) == 0 and np.ndim(hi) == 0:
            return f"[{float(lo)!r}, {float(hi)!r}]"
    except (TypeError, ValueError):
        pass
    return repr(value)


@dataclass(frozen=True, eq=False)
class Uncertainty:
    """Interval parameters of a ship; every argument is ``(low, high)`` or None.

    Parameters
    ----------
    resistance_factor : (float, float), optional
        ``k`` [-], > 0: the true resistance is ``k R(u - u_c)``.
    mass : (float, float), optional
        Total mass ``m`` [kg], added mass included, > 0. It replaces the model's
        ``mass + added_mass``, and must reach within a factor of 10 of it
        (:meth:`check`: wholly further off is a slip of units, not a ship).
    disturbance_force : (float, float), optional
        Bounds [N] of any time-varying extra force ``d(t)`` on the hull.
    current : (float, float), optional
        Bounds [m/s] of any time-varying current ``u_c(t)`` along the ship: R and the
        propeller's inflow act on ``u - u_c``.
    wake_fraction, thrust_deduction : (float, float), optional
        ``w`` and ``t`` [-] of the model's propeller, in ``[0, 1)``; they replace its own.

    Notes
    -----
    Each end may also be an array of shape ``(n,)``, one interval per scenario (a point
    where ``low == high``), as :func:`fuzzyship.monte_carlo` uses. The nominal line is
    the model at every interval's midpoint. The intervals need not hold the model's own
    parameters (``k = 1``, no force or current, its mass, its propeller's ``w`` and
    ``t``): a fouled hull may have ``k`` in ``[1.06, 1.07]``, and a Monte Carlo point is
    one value. The nominal lies between the bounds when :attr:`encloses_nominal` is True.
    """

    resistance_factor: tuple | None = None
    mass: tuple | None = None
    disturbance_force: tuple | None = None
    current: tuple | None = None
    wake_fraction: tuple | None = None
    thrust_deduction: tuple | None = None

    def __post_init__(self):
        for f in fields(self):
            object.__setattr__(self, f.name, _interval(f.name, getattr(self, f.name)))
        for name, low, what in (("resistance_factor", 0.0, "> 0"), ("mass", 0.0, "> 0")):
            iv = getattr(self, name)
            if iv is not None and np.any(iv[0] <= low):
                raise ParameterError(
                    f"uncertainty {name} = {_show(self._given(name))} must be {what} "
                    f"({KEYS[name]})"
                )
        factor = self.resistance_factor
        if factor is not None and np.any(factor[1] > RESISTANCE_FACTOR_SLIP):
            # a percentage (85, 115) would be a ship a hundred times as draggy, unseen
            raise ParameterError(
                f"uncertainty resistance_factor = {_show(self._given('resistance_factor'))} "
                f"exceeds {RESISTANCE_FACTOR_SLIP:g}: it is a factor on R, not a "
                "percentage (85 % to 115 % is (0.85, 1.15))")
        for name in PROPELLER_KEYS:
            iv = getattr(self, name)
            if iv is not None and (np.any(iv[0] < 0.0) or np.any(iv[1] >= 1.0)):
                raise ParameterError(
                    f"uncertainty {name} = {_show(self._given(name))} must lie in [0, 1)"
                )

    def _given(self, name):
        iv = getattr(self, name)
        return None if iv is None else (iv[0].tolist(), iv[1].tolist())

    @classmethod
    def from_mapping(cls, mapping) -> Uncertainty:
        """From a dict with the keys of :data:`KEYS` (an ``uncertainty:`` section).

        Parameters
        ----------
        mapping : dict or Uncertainty
            ``{key: (low, high)}`` intervals in the keys' SI units (see :data:`KEYS`);
            an :class:`Uncertainty` is returned as it is.
        """
        if isinstance(mapping, Uncertainty):
            return mapping
        if not isinstance(mapping, dict):
            raise ParameterError(
                f"uncertainty must be a mapping with keys {join(KEYS)}, got {mapping!r}"
            )
        check_keys(mapping, "uncertainty")
        return cls(**mapping)

    @property
    def empty(self) -> bool:
        """True when no interval is given."""
        return all(getattr(self, f.name) is None for f in fields(self))

    @property
    def encloses_nominal(self) -> bool:
        """True when the bounds are sure to enclose the nominal line as well.

        The nominal line is that of the mid-parameter ship: the TS model, not a
        member of the family. The comparison principle still puts it between the bounds
        when its right-hand side lies between theirs at every ``(t, u)``. For the
        resistance factor, the mass, the force, the wake fraction and the thrust
        deduction it does: the nominal lines lie between the supporting lines at the same
        speed, and every midpoint lies inside its interval. A current interval of
        positive width (in any scenario) breaks this. The nominal's line acts on
        ``u - c_mid`` and the bounds' lines on ``u - c_hi`` and ``u - c_lo``, so the
        order needs blended lines that do not decrease. A steep membership ramp from a
        tight rule to a loose one makes them decrease. The nominal may then leave the
        bounds, while the true speed of every member stays inside.

        Returns
        -------
        bool
            False when a current interval has ``low < high`` in some scenario.
        """
        return self.current is None or _is_point(self.current)

    def shifted(self, disturbance=None, current=None) -> Uncertainty:
        """The family under a known extra force and current on top of its own.

        A known disturbance ``d`` [N] or current ``c`` [m/s] is a point interval: the
        member ``m du/dt = T - k R(u - c - c') + d + d'``, with ``c'`` and ``d'`` in this
        family's intervals (0 where none is given), has ``c + c'`` in
        ``[c_lo + c, c_hi + c]`` and ``d + d'`` in ``[d_lo + d, d_hi + d]``. So both
        intervals are shifted (a missing one becomes the point ``(d, d)``, ``(c, c)``),
        and the bounds of the shifted family enclose every member under the known
        forcing.

        Parameters
        ----------
        disturbance : float or array_like of shape (n,), optional
            Known extra force on the hull [N], added to the thrust; one per scenario for
            shape ``(n,)``.
        current : float or array_like of shape (n,), optional
            Known water speed along the ship [m/s]; R acts on ``u - current``.
        """
        changes = {}
        for name, value in (("disturbance_force", disturbance), ("current", current)):
            if value is None:
                continue
            what = "disturbance" if name == "disturbance_force" else "current"
            x = check_real(what, value)
            if x.ndim > 1 or not np.all(np.isfinite(x)):
                raise ParameterError(
                    f"{what} must be a finite number or one per scenario (shape (n,)), got "
                    f"{value!r}"
                )
            iv = getattr(self, name)
            changes[name] = (x, x) if iv is None else (iv[0] + x, iv[1] + x)
        if not changes:
            return self
        return dataclasses.replace(self, **changes)

    def check(self, model, u0=None) -> None:
        """Refuse the combinations for which the worst-case argument does not hold.

        Parameters
        ----------
        model : SurgeModel
            The model the intervals are to be applied to.
        u0 : float or array_like, optional
            The start speeds [m/s] of a simulation, if known: a current that makes
            ``u - u_c`` negative is then refused only if it does so at the start (later,
            the engine reports a bound whose speed through the water leaves the range).

        Raises
        ------
        ParameterError
            A propeller key on a model without a propeller; a wake-fraction or current
            interval with a propeller whose ``K_T`` is not linear (its thrust is then
            not monotone in the inflow); a current interval wider than the speed range
            (no speed keeps every member's speed through the water inside it); a
            current on a model without an astern range
            that makes ``u - u_c`` negative; a current interval with a resistance curve
            not known to increase that samples show to decrease where the members'
            speeds through the water reach (:func:`current_interval_reason`). A point
            interval (``low == high``), such as a known current, needs neither a linear
            ``K_T`` nor an increasing curve: there is nothing to take a worst case over.
        """
        if self.mass is not None:
            # it replaces the model's mass: an order of magnitude off is a slip of
            # units (tonnes as kg), not a loaded ship, and would otherwise go unseen
            own = float(model.total_mass)
            low, high = (np.asarray(end, dtype=float) / own for end in self.mass)
            # the whole interval beyond the factor, one way or the other
            off = np.where(low > MASS_SLIP, low, np.where(high < 1.0 / MASS_SLIP,
                                                             high, 1.0))
            if np.any(off != 1.0):
                worst = float(np.ravel(off)[np.argmax(np.abs(np.log(np.ravel(off))))])
                error = ParameterError(
                    f"uncertainty mass = {_show(self._given('mass'))} kg is "
                    f"{worst if worst > 1 else 1 / worst:.0f} times "
                    f"{'larger' if worst > 1 else 'smaller'} than the total mass of model "
                    f"{model.name!r}, {own:.6g} kg (mass + added_mass), which it replaces: "
                    "check the units of the interval and of the mass itself ("
                    + ("the interval in tonnes given as kg, or the mass in kg under a "
                       "file's units: {mass: tonnes}?" if worst < 1 else
                       "the mass in tonnes given as kg, or the interval in kg under a file's "
                       "units: {mass: tonnes}?")
                    + f"); it must reach within a factor of {MASS_SLIP:g} of that mass"
                )
                error.key = "uncertainty.mass"
                raise error
        prop = model.propeller
        for name in PROPELLER_KEYS:
            if getattr(self, name) is not None and prop is None:
                raise ParameterError(
                    f"uncertainty {name} needs a propeller, but model {model.name!r} has none"
                )
        # a point (low == high in every scenario) is one value: nothing to be monotone in
        spread_wake = self.wake_fraction is not None and not _is_point(self.wake_fraction)
        spread_current = self.current is not None and not _is_point(self.current)
        if prop is not None and prop.degree > 1 and (spread_wake or spread_current):
            raise ParameterError(
                f"uncertainty in the wake fraction or the current needs a linear K_T (the "
                f"thrust is then monotone in the inflow); model {model.name!r} has K_T of "
                f"degree {prop.degree}"
            )
        if self.current is not None:
            lo, hi = model.speed_range
            c_lo, c_hi = self.current
            wide = np.asarray(c_hi - c_lo, dtype=float)
            if np.any(wide > hi - lo):
                raise ParameterError(
                    f"uncertainty current = {_show(self._given('current'))} m/s is "
                    f"{float(np.max(wide)):.6g} m/s wide, wider than the speed_range "
                    f"[{lo!r}, {hi!r}] m/s of model {model.name!r}: no speed keeps the speed "
                    "through the water u - u_c in the range under every current of it, so "
                    "no bound could start; narrow the current interval or widen the range")
            starts_below = (u0 is None or np.any(np.asarray(u0, dtype=float) - c_hi < lo))
            if lo >= 0.0 and np.any(c_hi > 0.0) and starts_below:
                raise ParameterError(
                    f"uncertainty current = {_show(self._given('current'))} m/s makes the "
                    f"speed through the water u - u_c negative near rest, but model "
                    f"{model.name!r} has no astern range (speed_range starts at {lo!r} "
                    "m/s): add an astern regime, bound the current by 0 from above, or "
                    "give it to simulate with start speeds u0 >= the current's upper end"
                )
            if current_interval_reason(model, self):
                # not proved: refuse a curve that samples show to fall
                falls = _falling_speed(model, self)
                if falls is not None:
                    a, b = _member_water_speeds(model, self)
                    raise ParameterError(
                        "uncertainty current needs a resistance curve that increases with "
                        f"speed on [{a:.6g}, {b:.6g}] m/s, the speeds through the water its "
                        "members reach (R(u - u_c) is then bounded at the current's ends, "
                        f"docs/uncertainty.md §3); the curve of model {model.name!r} "
                        f"decreases near u = {falls:.6g} m/s"
                    )


#: How far [-] a mass given beside a model's own (an uncertainty's mass interval,
#: ``fuzzyship fit --mass``) may lie wholly from its total mass, as a factor: beyond it, a
#: slip of units is far likelier than a ship.
MASS_SLIP = 10.0

#: Largest resistance factor [-] an interval may reach: a fouled or loaded hull is some
#: tens of per cent off its curve, and 85 to 115 given for 0.85 to 1.15 a slip.
RESISTANCE_FACTOR_SLIP = 10.0


def current_interval_reason(model, uncertainty: Uncertainty) -> str:
    """Why the worst case of ``uncertainty``'s current interval is not proved for
    ``model``, or "" when it is, or when the current is a point or not given.

    The lower bound evaluates the upper supporting line at ``u - c_lo`` and holds while
    that is in the speed range; a member's speed through the water ``u - c`` then lies
    in ``[lo - w, hi]``, ``w = c_hi - c_lo``, and ``R(u - c) <= R(u - c_lo)`` needs R to
    increase there (the upper bound mirrors it, on ``[lo, hi + w]``;
    ``docs/uncertainty.md`` §3). That is proved for a curve that increases by
    construction (:attr:`~fuzzyship.curves.ResistanceCurve.increasing`); for any
    other, it is seen at samples only (:meth:`Uncertainty.check` refuses a curve they
    show to fall).
    """
    if uncertainty.current is None or _is_point(uncertainty.current):
        return ""  # one current: nothing to take a worst case over
    if model.curve.increasing:
        return ""
    lo, hi = _member_water_speeds(model, uncertainty)
    return (f"current interval: the resistance curve is not known to increase, and the "
            f"worst case at the current's ends needs it to on [{lo:.6g}, {hi:.6g}] m/s, "
            "the speeds through the water the members reach; it was seen to at samples "
            "only (docs/uncertainty.md §3)")


def _member_water_speeds(model, uncertainty: Uncertainty) -> tuple[float, float]:
    """``[lo - w, hi + w]`` [m/s], ``w`` the current interval's widest width, within the
    curve's domain: the speeds through the water at which the bounds' worst case at the
    current's ends compares R."""
    lo, hi = model.speed_range
    width = float(np.max(np.asarray(uncertainty.current[1]) - np.asarray(uncertainty.current[0])))
    d_lo, d_hi = model.curve.domain
    return max(lo - width, d_lo), min(hi + width, d_hi)


def _falling_speed(model, uncertainty: Uncertainty) -> float | None:
    """A speed [m/s] at which samples show the curve fall, on the speeds through the
    water of :func:`_member_water_speeds` (20,001 samples, and 20,001 more on the speed
    range), or None."""
    a, b = _member_water_speeds(model, uncertainty)
    u = np.union1d(np.linspace(a, b, 20001), np.linspace(*model.speed_range, 20001))
    value = model.curve(u)
    # below rounding of the values, a flat stretch is not a decrease
    drops = np.flatnonzero(np.diff(value) < -1e-12 * np.max(np.abs(value)))
    return float(u[drops[0]]) if drops.size else None


def _with_key_check(init):
    """``Uncertainty.__init__`` that names a misspelt keyword, as the YAML keys are named
    (the dataclass's own says only "unexpected keyword argument")."""

    @functools.wraps(init)
    def checked(self, *args, **kwargs):
        check_keys(kwargs, "Uncertainty")
        init(self, *args, **kwargs)

    return checked


Uncertainty.__init__ = _with_key_check(Uncertainty.__init__)


def check_keys(mapping, what: str) -> None:
    """Refuse keys of ``mapping`` that are not in :data:`KEYS`, naming the closest one."""
    unknown = [k for k in mapping if k not in KEYS]
    if unknown:
        hints = ", ".join(f"{k!r}" + did_you_mean(k, KEYS, cutoff=0.6) for k in unknown)
        raise ParameterError(f"unknown {what} key {hints}; allowed: {join(KEYS)}")


def _is_point(iv) -> bool:
    return bool(np.all(iv[0] == iv[1]))


def _mid(iv, default):
    if iv is None:
        return np.asarray(default, dtype=float), np.asarray(default, dtype=float)
    return iv


def line_rows(model, uncertainty: Uncertainty | None = None) -> np.ndarray:
    """Each line's worst-case parameters for the engine, ``(rows, 3, engine.U_FIELDS)``.

    ``rows`` is 1, or ``n`` when an interval is given per scenario. Without uncertainty
    the rows reproduce the model itself: no shift, factor 1, no extra force, its total
    mass and its propeller's ``w`` and ``t``. The nominal row (index 0) is every
    interval's midpoint, a member's parameters whether or not the box holds the model's
    own; see :attr:`Uncertainty.encloses_nominal` for when it lies between the bounds.
    """
    return parameter_rows(model.total_mass, model.propeller, uncertainty)


def parameter_rows(mass: float, propeller=None,
                   uncertainty: Uncertainty | None = None) -> np.ndarray:
    """:func:`line_rows` for a ship given by its total mass and propeller.

    For callers with a blend table but no :class:`~fuzzyship.model.SurgeModel`, such as
    the paper's linear bounding solutions (:mod:`fuzzyship.bounds`).

    Parameters
    ----------
    mass : float
        Total surge mass, added mass included [kg].
    propeller : Propeller, optional
        Its wake fraction and thrust deduction [-] fill the propeller fields.
    uncertainty : Uncertainty, optional
        Intervals of the parameters (default: none).

    Returns
    -------
    ndarray
        ``(rows, 3, engine.U_FIELDS)``, as :func:`line_rows`.
    """
    unc = uncertainty if uncertainty is not None else Uncertainty()
    prop = propeller
    w0 = prop.wake_fraction if prop is not None else 0.0
    t0 = prop.thrust_deduction if prop is not None else 0.0
    k_lo, k_hi = _mid(unc.resistance_factor, 1.0)
    m_lo, m_hi = _mid(unc.mass, mass)
    d_lo, d_hi = _mid(unc.disturbance_force, 0.0)
    c_lo, c_hi = _mid(unc.current, 0.0)
    w_lo, w_hi = _mid(unc.wake_fraction, w0)
    t_lo, t_hi = _mid(unc.thrust_deduction, t0)
    parts = (k_lo, k_hi, m_lo, m_hi, d_lo, d_hi, c_lo, c_hi, w_lo, w_hi, t_lo, t_hi)
    n = max(np.size(p) for p in parts)
    (k_lo, k_hi, m_lo, m_hi, d_lo, d_hi, c_lo, c_hi, w_lo, w_hi, t_lo, t_hi) = (
        np.broadcast_to(p, (n,)) for p in parts)
    spread = any(getattr(unc, f.name) is not None for f in fields(unc)
                 if f.name in (*PROPELLER_KEYS, "current"))
    sel = 1.0 if spread else 0.0
    rows = np.zeros((n, 3, engine.U_FIELDS))
    mid = [0.5 * (a + b) for a, b in ((k_lo, k_hi), (m_lo, m_hi), (d_lo, d_hi),
                                      (c_lo, c_hi), (w_lo, w_hi), (t_lo, t_hi))]
    k_mid, m_mid, d_mid, c_mid, w_mid, t_mid = mid
    # nominal: the mid-parameter ship
    rows[:, 0] = np.stack([c_mid, k_mid, k_mid, d_mid, m_mid, m_mid, 0 * k_mid, 1 - w_mid,
                           1 - w_mid, c_mid, c_mid, 1 - t_mid, 1 - t_mid], axis=-1)
    # lower speed: the most resistance, the least force, the heaviest ship while the net
    # force pushes and the lightest while it brakes (docs/uncertainty.md)
    rows[:, 1] = np.stack([c_lo, k_hi, k_lo, d_lo, m_hi, m_lo, -sel + 0 * k_lo, 1 - w_hi,
                           1 - w_lo, c_lo, c_hi, 1 - t_hi, 1 - t_lo], axis=-1)
    # upper speed: the mirror image
    rows[:, 2] = np.stack([c_hi, k_lo, k_hi, d_hi, m_lo, m_hi, sel + 0 * k_lo, 1 - w_hi,
                           1 - w_lo, c_lo, c_hi, 1 - t_lo, 1 - t_hi], axis=-1)
    return rows


def known_forcing_rows(rows, disturbance=0.0, current=0.0) -> np.ndarray:
    """Parameter rows under a known extra force and current, as a new array.

    The rows of :func:`line_rows` for :meth:`Uncertainty.shifted`: a known
    disturbance ``d`` [N] adds to every line's extra force (``U_FORCE``), and a known
    current ``c`` [m/s] to the speed shift at which R acts and to the propeller's
    current corners (``U_SHIFT``, ``U_C1``, ``U_C2``). The rows equal
    ``line_rows(model, unc.shifted(d, c))`` in every field but ``U_SEL``, which may stay 0
    where that gives +-1; it then chooses among equal corners (``W1 == W2``,
    ``C1 == C2``), so the accelerations are the same. No :class:`Uncertainty` is built.

    Parameters
    ----------
    rows : ndarray, shape (..., engine.U_FIELDS)
        Parameter rows, e.g. one line's row of :func:`line_rows`.
    disturbance, current : float or ndarray
        Broadcast against ``rows[..., 0]``.

    Returns
    -------
    ndarray
        C-contiguous float64 rows of the broadcast shape ``(..., engine.U_FIELDS)``.
    """
    if type(disturbance) is float and type(current) is float and rows.ndim == 1:
        # one row and two numbers: the plain-float path of SurgeModel.step
        out = rows.copy()
        out[engine.U_FORCE] += disturbance
        out[engine.U_SHIFT] += current
        out[engine.U_C1] += current
        out[engine.U_C2] += current
        return out
    rows = np.asarray(rows, dtype=float)
    shape = np.broadcast_shapes(rows.shape[:-1], np.shape(disturbance), np.shape(current))
    out = np.array(np.broadcast_to(rows, (*shape, rows.shape[-1])), dtype=float, order="C")
    out[..., engine.U_FORCE] += disturbance
    for k in (engine.U_SHIFT, engine.U_C1, engine.U_C2):
        out[..., k] += current
    return out
