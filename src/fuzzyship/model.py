"""The Takagi-Sugeno surge model ``m du/dt = T - R(u)`` with guaranteed speed bounds.

Structure
---------
* Each *regime* (``manoeuvring``, ``sea``, ``astern``, ...) has a membership function
  ``mu_r(u)`` in a scikit-fuzzy shape.
* Each regime's support (clipped to the speed range) is split into *rules*: triangular
  weights ``h_k(u)`` on nodes ``p`` from :func:`~fuzzyship.partition.rule_nodes`. The
  linearization interval of rule ``k`` is the support ``[p[k-1], p[k+1]]`` of its
  weight, and its speed band is <= the tolerance.
* Rule ``k`` of regime ``r`` fires with weight ``mu_r(u) * h_k(u)``; weights are
  normalised by ``sum_r mu_r(u)``, which is > 0 everywhere on the range (checked when
  the model is built).

Every rule carries three parallel lines of slope ``a_k`` (``docs/ts_model.md``): the upper
and lower supporting lines and, between them, the nominal line through the exact
``R(p_k)`` at its peak node. Blending each family gives

    R_lo(u) <= R_nom(u) <= R_hi(u)   and   R_lo(u) <= R(u) <= R_hi(u),

because every weight that is non-zero at ``u`` belongs to a rule whose interval
contains ``u``. By the comparison principle the speeds of ``m du/dt = T - R_hi(u)`` and
``m du/dt = T - R_lo(u)`` enclose the true speed, also with state feedback
``T = f(t, u)``, while both stay in the speed range.

This module holds the model and its evaluation; time integration lives in
:mod:`fuzzyship.simulate`.
"""

from __future__ import annotations

import contextlib
import functools
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

from . import blend, engine
from .blend import BlendTable
from .curves import ResistanceCurve, as_curve
from .errors import (
    REAL_SCALARS,
    DomainError,
    DomainWarning,
    FuzzyshipError,
    LinearizationWarning,
    ParameterError,
    brief_repr,
    check_finite,
    check_positive,
    check_real,
    warn_at_caller,
)
from .linearize import Linearization, exponential_band, linearize
from .membership import Membership
from .partition import MIN_CELL_FRACTION, min_cell_width, rule_nodes
from .propulsion import engine_computes_its_thrust, shaft_speed_limit
from .uncertainty import Uncertainty, known_forcing_rows, line_rows

__all__ = ["Regime", "Rule", "LocalModel", "SurgeModel", "LINES", "DIP_SLOPE_SHARE",
           "zoh_factor", "check_coverage"]

#: The names of the three blended lines, by the speed bound each gives: the nominal
#: line (each rule's line through R at its node), ``'lower_bound'`` (the upper
#: supporting lines, more resistance) and ``'upper_bound'`` (the lower supporting
#: lines). Index ``i`` is the blend table's line ``i``; this is
#: :data:`fuzzyship.blend.LINE_NAMES` itself, their one home. The old names ``'upper'``
#: and ``'lower'`` (the resistance lines) are deprecated
#: (:func:`fuzzyship.blend.line_index`).
LINES = blend.LINE_NAMES

#: The share [-] of the blend's largest rule slope by which a line must decrease at a
#: speed before :meth:`SurgeModel.jacobian` warns of its unstable pole
#: (:class:`~fuzzyship.errors.LinearizationWarning`, docs/ts_model.md §6).
DIP_SLOPE_SHARE = 1e-4
_LINE_INDEX = {name: i for i, name in enumerate(LINES)}
_NOMINAL = LINES[0]  # the default of step's line, the same object

# Types that take the scalar path of derivative() and step().
_SCALARS = (float, int, np.float64)
_INF = math.inf


def _finite(x) -> bool:
    """``math.isfinite``, False for an int beyond the floats."""
    try:
        return math.isfinite(x)
    except OverflowError:
        return False


def _as_plain_scalars(u, thrust, dt, line, disturbance, current):
    """:meth:`SurgeModel.step`'s scalar arguments as floats and a str, or None where one
    is not a real scalar (then the array path checks it): any
    :data:`~fuzzyship.errors.REAL_SCALARS` but a bool."""
    numbers_given = (u, thrust, dt, disturbance) + (() if current is None else (current,))
    # a bool is a Real, but not a speed, force or time: refused
    if not isinstance(line, str) or not all(
            isinstance(x, REAL_SCALARS) and not isinstance(x, (bool, np.bool_))
            for x in numbers_given):
        return None
    try:
        return (float(u), float(thrust), float(dt), str.__str__(line), float(disturbance),
                None if current is None else float(current))
    except OverflowError:  # an int beyond the floats: the array path names it
        return None


def _as_given(u, value):
    """``value`` as a float when ``u`` was a plain number (any real scalar, numpy's
    too), else the array as it is."""
    return float(value) if isinstance(u, REAL_SCALARS) else value
# the engine's settings, bound once for the scalar step (a module lookup each costs)
_RTOL, _MAX_STEPS, _NO_FORCE = engine.RTOL, engine.MAX_STEPS, engine.no_user_force

# No disturbance or current in SurgeModel.step's array path.
_ZERO = np.zeros(())
_ZERO.flags.writeable = False

# What SurgeModel.step does when the speed leaves the range within a step.
_EXIT_MODES = ("raise", "clip", "warn")
_RAISE = _EXIT_MODES[0]

# Smallest total firing strength accepted on the range: below it normalisation would
# divide by (almost) zero.
_MIN_FIRING = 1e-9

# band_above: grid points per interval, and the relative margin of its slopes and gaps
# (the convention of SurgeModel.contraction_rate).
_BAND_POINTS = 20001
_BAND_SAFETY = 1e-3


def _band_key(unc):
    """``(k_lo, k_hi, c_lo, c_hi, d_hi - d_lo)`` of ``unc`` for the band, as floats.

    Per-scenario intervals are replaced by their hull, which covers every scenario.
    """
    def hull(iv, default):
        if iv is None:
            return default, default
        return float(np.min(iv[0])), float(np.max(iv[1]))

    if unc is None:
        return (1.0, 1.0, 0.0, 0.0, 0.0)
    k_lo, k_hi = hull(unc.resistance_factor, 1.0)
    c_lo, c_hi = hull(unc.current, 0.0)
    d_lo, d_hi = hull(unc.disturbance_force, 0.0)
    return (k_lo, k_hi, c_lo, c_hi, d_hi - d_lo)


def _keyed(error: FuzzyshipError, key: str) -> FuzzyshipError:
    """``error`` with its ``key`` attribute set: the API parameter path it concerns."""
    error.key = key
    return error


@contextlib.contextmanager
def _key(key: str):
    """Give every fuzzyship error raised inside that has no ``key`` yet the key ``key``."""
    try:
        yield
    except FuzzyshipError as exc:
        if getattr(exc, "key", None) is None:
            exc.key = key
        raise


def _speed_text(u: float) -> str:
    return f"{u!r} m/s"


def check_coverage(regimes, speed_range, *, speed: Callable[[float], str] = _speed_text
                   ) -> None:
    """Refuse a speed of the range at which no regime fires, naming the regimes on
    either side of the gap.

    Normalising the firing strengths would divide by (almost) zero there. The check
    probes a grid of 4001 speeds, every membership corner and every support end (the
    total of piecewise-linear shapes is smallest at a corner).

    Parameters
    ----------
    regimes : sequence of Regime
        The regimes, in order (their positions name them in the message).
    speed_range : (float, float)
        ``(lo, hi)`` [m/s].
    speed : callable, optional
        Formats a speed [m/s] for the message (default ``'4.0 m/s'``); a config
        passes one that writes the file's units.

    Raises
    ------
    ParameterError
        With ``key = 'regimes[i].membership'``: the regime that ends before the gap
        (or, if none does, the one that starts after it).
    """
    lo, hi = (float(x) for x in speed_range)
    probe = [np.linspace(lo, hi, 4001)]
    for r in regimes:
        probe.append(np.asarray(r.membership.breakpoints, dtype=float))
        probe.append(np.asarray(r.membership.support, dtype=float))
    u = np.concatenate([p[np.isfinite(p)] for p in probe])
    u = np.unique(np.clip(u, lo, hi))
    total = np.sum([r.membership(u) for r in regimes], axis=0)
    j = int(np.argmin(total))
    if total[j] >= _MIN_FIRING:
        return
    gap = float(u[j])
    left = [(r.membership.support[1], i) for i, r in enumerate(regimes)
            if r.membership.support[1] <= gap]
    right = [(r.membership.support[0], i) for i, r in enumerate(regimes)
             if r.membership.support[0] >= gap]
    sides = []
    if left:
        end, i = max(left)
        sides.append(f"{regimes[i].name!r} (regimes[{i}]) ends at {speed(float(end))}")
    if right:
        start, i = min(right)
        sides.append(f"{regimes[i].name!r} (regimes[{i}]) starts at {speed(float(start))}")
    culprit = max(left)[1] if left else min(right)[1] if right else 0
    detail = "; ".join(sides) if sides else "no membership is positive there"
    raise _keyed(ParameterError(
        f"no regime fires at u = {speed(gap)} (the memberships of regimes "
        f"{[r.name for r in regimes]} sum to {float(total[j]):.3g} there): {detail}. Every "
        f"speed of speed_range [{speed(lo)}, {speed(hi)}] needs a regime, so neighbouring "
        "memberships must overlap"), f"regimes[{culprit}].membership")


@dataclass(frozen=True)
class Regime:
    """A named speed regime with its membership function.

    Parameters
    ----------
    name : str
        For example ``"manoeuvring"``, ``"sea"`` or ``"astern"``.
    membership : Membership
        Its membership over speed [m/s] (a scikit-fuzzy shape).
    nodes : sequence of float, optional
        Rule nodes [m/s] inside the regime; by default they come from
        :func:`~fuzzyship.partition.rule_nodes` for the model's tolerance. Given
        nodes must start and end at the regime's support (clipped to the range).
    """

    name: str
    membership: Membership
    nodes: tuple[float, ...] | None = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.strip():
            raise ParameterError(f"regime name must be a non-empty string, got {self.name!r}")
        if not isinstance(self.membership, Membership):
            raise ParameterError(
                f"regime {self.name!r}: membership must be a fuzzyship.Membership, "
                f"got {self.membership!r}"
            )
        if self.nodes is not None:
            nodes = check_finite(f"regime {self.name!r} nodes", self.nodes)
            if nodes.ndim != 1 or len(nodes) < 2 or np.any(np.diff(nodes) <= 0):
                raise ParameterError(
                    f"regime {self.name!r}: nodes must be >= 2 strictly increasing speeds, "
                    f"got {list(self.nodes)!r}"
                )
            object.__setattr__(self, "nodes", tuple(float(x) for x in nodes))


@dataclass(frozen=True)
class Rule:
    """One Takagi-Sugeno rule: *if u is <regime> and near <peak> then R ~ a*u + c*.

    Attributes
    ----------
    regime : str
        Name of the regime the rule belongs to.
    index : int
        Position of the rule within its regime.
    interval : tuple of float
        Linearization interval ``(u_a, u_b)`` [m/s]; it covers the support of the
        rule's weight.
    hat : tuple of float or None
        ``(left, peak, right)`` of the triangular weight ``trimf`` inside the regime
        [m/s]; ``None`` when the regime is a single rule (weight 1).
    membership : Membership
        The regime's membership; the rule's weight is ``membership(u) * hat(u)``.
    linearization : Linearization
        Secant, tangent and supporting lines of R on :attr:`interval`.
    nominal_intercept : float
        Intercept [N] of the rule's nominal line, of slope :attr:`slope`: the line
        through ``(p, R(p))`` at the peak node ``p`` (``docs/ts_model.md`` §1), between
        the lower and upper intercepts.
    nominal_speed : float or None
        The speed [m/s] where the nominal line meets R (None: the midline).
    """

    regime: str
    index: int
    interval: tuple[float, float]
    hat: tuple[float, float, float] | None
    membership: Membership
    linearization: Linearization
    #: Intercept [N] of the nominal line (slope :attr:`slope`); default the midline.
    nominal_intercept: float = math.nan
    #: Speed [m/s] at which the nominal line meets R exactly (the peak node, or 0 for a
    #: one-rule regime that contains it); None for the midline.
    nominal_speed: float | None = None

    def __post_init__(self):
        if math.isnan(self.nominal_intercept):
            object.__setattr__(self, "nominal_intercept",
                               self.linearization.midline_intercept)

    @property
    def slope(self) -> float:
        """Slope ``a`` of all three lines [N s/m]."""
        return self.linearization.slope

    @property
    def upper_intercept(self) -> float:
        """Intercept of the upper resistance line [N]: the line ``'lower_bound'`` (the
        *lower* speed bound) uses it."""
        return self.linearization.upper_intercept

    @property
    def lower_intercept(self) -> float:
        """Intercept of the lower resistance line [N]: the line ``'upper_bound'`` (the
        *upper* speed bound) uses it."""
        return self.linearization.lower_intercept

    @property
    def speed_band(self) -> float:
        """``(upper - lower)/slope`` [m/s], the rule's steady band, eq. (1.17)."""
        return self.linearization.speed_band

    def weight(self, u) -> np.ndarray:
        """Un-normalised firing strength ``mu_regime(u) * hat(u)`` [-] at speeds ``u`` [m/s]."""
        u = check_real("u", u)
        w = self.membership(u)
        if self.hat is not None:
            left, peak, right = self.hat
            rise = (u - left) / (peak - left) if peak > left else np.ones_like(u)
            fall = (right - u) / (right - peak) if right > peak else np.ones_like(u)
            w = w * np.clip(np.minimum(rise, fall), 0.0, 1.0)
        return w


def zoh_factor(rate: float, dt: float) -> float:
    """``(exp(rate dt) - 1)/rate`` [s], the zero-order-hold input factor of ``x' = rate x``.

    Computed as ``dt * expm1(x)/x`` with ``x = rate dt``, which keeps full precision as
    ``x -> 0`` (where ``exp(x) - 1`` would cancel), and equals its limit ``dt`` at
    ``rate = 0``.

    Parameters
    ----------
    rate : float
        The continuous-time coefficient ``A`` [1/s].
    dt : float
        The sample time [s].
    """
    x = rate * dt
    return dt if x == 0.0 else dt * math.expm1(x) / x


@dataclass(frozen=True)
class LocalModel:
    """Affine local model of one rule (or a linearization), continuous or sampled.

    Continuous time (``dt is None``): ``du/dt = A u + B T + affine``, output
    ``y = C u + D T``. Sampled (``dt`` [s] given): the zero-order-hold discretisation of
    that model for thrust held constant over each sample,
    ``u[k+1] = A u[k] + B T[k] + affine``, with ``A = exp(A_c dt)``, ``B = phi B_c`` and
    ``affine = phi affine_c``, where ``phi = (exp(A_c dt) - 1)/A_c`` [s]
    (:func:`zoh_factor`; ``dt`` as ``A_c -> 0``). It is exact for the affine model, so
    it agrees with ``scipy.signal.cont2discrete(..., method="zoh")`` with the affine
    term as an input column of ones.

    Attributes
    ----------
    regime : str
        The rule's regime (for a linearization, the dominant regime at ``u0``).
    interval : (float, float)
        The rule's linearization interval [m/s]; ``(u0, u0)`` for a linearization.
    A : ndarray, shape (1, 1)
        ``-a/m`` [1/s] in continuous time, with ``a`` the slope [N s/m] and ``m`` the
        total mass [kg]; ``exp(-a dt/m)`` [-] when sampled.
    B : ndarray, shape (1, 1)
        ``1/m`` [1/kg] = [m/s^2 per N] in continuous time; ``phi/m`` [m/s per N] when
        sampled.
    C : ndarray, shape (1, 1)
        Output matrix, 1 [-] (the output is the speed [m/s]).
    D : ndarray, shape (1, 1)
        Feedthrough, 0 [m/s per N].
    affine : float
        ``-c/m`` [m/s^2] with ``c`` [N] the nominal intercept (for a linearization, the
        term that matches the blend to first order at ``u0``); ``phi (-c/m)`` [m/s]
        when sampled.
    affine_lower_speed, affine_upper_speed : float
        The same, in [m/s^2] ([m/s] when sampled), with the upper and the lower
        intercepts: the models whose speeds bound the true one.
    dt : float or None
        The sample time [s], or None for continuous time.
    """

    regime: str
    interval: tuple[float, float]
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    affine: float
    affine_lower_speed: float
    affine_upper_speed: float
    dt: float | None = None

    def discretize(self, dt: float) -> LocalModel:
        """The zero-order-hold model for sample time ``dt`` [s] > 0 (see the class).

        Parameters
        ----------
        dt : float
            Sample time [s], > 0.

        Raises
        ------
        ParameterError
            For a ``dt`` that is not a finite number > 0, or a model already sampled.
        """
        if self.dt is not None:
            raise ParameterError(
                f"this local model is already sampled with dt = {self.dt!r} s; discretize "
                "the continuous one"
            )
        dt = check_positive("dt", dt)
        rate = float(self.A[0, 0])
        phi = zoh_factor(rate, dt)
        return LocalModel(
            regime=self.regime,
            interval=self.interval,
            A=np.array([[math.exp(rate * dt)]]),
            B=self.B * phi,
            C=self.C.copy(),
            D=self.D.copy(),
            affine=self.affine * phi,
            affine_lower_speed=self.affine_lower_speed * phi,
            affine_upper_speed=self.affine_upper_speed * phi,
            dt=dt,
        )


@dataclass(frozen=True, eq=False)
class SurgeModel:
    """Takagi-Sugeno surge model ``(mass + added_mass) du/dt = T - R(u)``.

    Parameters
    ----------
    mass : float
        Rigid-body mass [kg], > 0.
    curve : ResistanceCurve or callable
        Hull resistance R(u) [N] of surge speed u [m/s]: a
        :class:`~fuzzyship.curves.PowerLaw`, :class:`~fuzzyship.curves.PolynomialResistance`,
        :class:`~fuzzyship.curves.TabulatedResistance` or any callable. (The model's
        own :meth:`resistance` is the Takagi-Sugeno blend that approximates it.)
    speed_range : (float, float)
        Speeds [m/s] on which the model is defined and its bounds are valid.
    tolerance : float
        Largest speed band ``(upper - lower)/slope`` a rule may carry [m/s].
    regimes : sequence of Regime, or mapping name -> Membership
        At least one; their memberships must cover the speed range without gaps.
    added_mass : float, optional
        Surge added mass [kg], >= 0 (default 0).
    name : str, optional
        A label for plots and reports.
    propeller : Propeller, optional
        Turns shaft speed into thrust, so the model can be driven by a shaft speed
        (``simulate(..., shaft_speed=...)`` [rev/s]).
    uncertainty : Uncertainty or mapping, optional
        Interval parameters (resistance factor, total mass, disturbance force, current,
        wake fraction, thrust deduction; see :class:`~fuzzyship.uncertainty.Uncertainty`).
        :meth:`simulate` then bounds the speed of every ship in the family.
    """

    mass: float
    curve: ResistanceCurve
    speed_range: tuple[float, float]
    tolerance: float
    regimes: tuple[Regime, ...]
    added_mass: float = 0.0
    name: str = "ship"
    propeller: object | None = None
    uncertainty: Uncertainty | None = None
    rules: tuple[Rule, ...] = field(init=False)
    #: The blended lines as compiled tables (:class:`~fuzzyship.blend.BlendTable`).
    table: BlendTable = field(init=False, repr=False)

    def __post_init__(self):
        # every error names the parameter it concerns in its ``key`` attribute
        set_ = object.__setattr__
        with _key("mass"):
            set_(self, "mass", check_positive("mass", self.mass))
        with _key("added_mass"):
            set_(self, "added_mass", check_positive("added_mass", self.added_mass,
                                                    allow_zero=True))
        with _key("curve"):
            set_(self, "curve", as_curve(self.curve))
        with _key("tolerance"):
            set_(self, "tolerance", check_positive("tolerance", self.tolerance))
        with _key("speed_range"):
            set_(self, "speed_range", self._checked_range(self.speed_range))
        with _key("regimes"):
            set_(self, "regimes", self._checked_regimes(self.regimes))
        if self.propeller is not None and not hasattr(self.propeller, "net_thrust"):
            raise _keyed(ParameterError(
                f"propeller must be a fuzzyship.Propeller, got {self.propeller!r}"), "propeller")
        if self.uncertainty is not None:
            with _key("uncertainty"):
                unc = Uncertainty.from_mapping(self.uncertainty)
                unc.check(self)
            set_(self, "uncertainty", None if unc.empty else unc)
        self._check_coverage()
        rules, packed = self._build_rules()
        set_(self, "rules", rules)
        lo, hi = self.speed_range
        kinks = np.unique(np.concatenate(
            [nodes for _, nodes, _ in packed]
            + [np.asarray(r.membership.breakpoints, dtype=float) for r in self.regimes]))
        kinks = kinks[(kinks > lo) & (kinks < hi)]
        set_(self, "table", BlendTable.build(self.speed_range, packed, self._end_slopes(),
                                             kinks, max(r.slope for r in rules)))

    # -- construction -------------------------------------------------------------

    def _checked_range(self, speed_range):
        try:
            lo, hi = speed_range
        except (TypeError, ValueError):
            raise ParameterError(
                f"speed_range must be a pair (low, high) [m/s], got {speed_range!r}"
            ) from None
        lo = float(check_finite("speed_range[0]", lo))
        hi = float(check_finite("speed_range[1]", hi))
        if not lo < hi:
            raise ParameterError(f"speed_range must have low < high, got {speed_range!r}")
        dlo, dhi = self.curve.domain
        if lo < dlo or hi > dhi:
            raise ParameterError(
                f"speed_range {[lo, hi]!r} m/s leaves the resistance curve's domain "
                f"[{dlo!r}, {dhi!r}] m/s"
            )
        return (lo, hi)

    def _checked_regimes(self, regimes):
        if isinstance(regimes, Mapping):
            regimes = [Regime(name, mf) for name, mf in regimes.items()]
        if isinstance(regimes, (str, bytes)) or not isinstance(regimes, Sequence):
            raise ParameterError(f"regimes must be a sequence of Regime, got {regimes!r}")
        regimes = tuple(regimes)
        if not regimes:
            raise ParameterError("regimes must hold at least one regime")
        seen = set()
        for i, r in enumerate(regimes):
            if not isinstance(r, Regime):
                raise _keyed(ParameterError(f"regimes must hold Regime objects, got {r!r}"),
                             f"regimes[{i}]")
            if r.name in seen:
                raise _keyed(ParameterError(f"regime name {r.name!r} is used twice"),
                             f"regimes[{i}].name")
            seen.add(r.name)
            with _key(f"regimes[{i}].membership"):
                self._regime_interval(r)  # validates the support
        return regimes

    def _regime_interval(self, regime: Regime) -> tuple[float, float]:
        """The regime's support clipped to the range; compact supports must fit in it."""
        lo, hi = self.speed_range
        s0, s1 = regime.membership.support
        tol = 1e-12 * max(1.0, abs(lo), abs(hi))
        if (math.isfinite(s0) and s0 < lo - tol) or (math.isfinite(s1) and s1 > hi + tol):
            raise ParameterError(
                f"regime {regime.name!r}: membership support [{s0!r}, {s1!r}] m/s leaves "
                f"speed_range [{lo!r}, {hi!r}] m/s; rules outside the range cannot be bounded"
            )
        a, b = max(s0, lo), min(s1, hi)
        if not a < b:
            raise ParameterError(
                f"regime {regime.name!r}: membership support [{s0!r}, {s1!r}] m/s does not "
                f"overlap speed_range [{lo!r}, {hi!r}] m/s"
            )
        return (a, b)

    def _check_coverage(self):
        """Refuse a speed at which no regime fires (:func:`check_coverage`)."""
        check_coverage(self.regimes, self.speed_range)

    def _build_rules(self):
        """The rules, and per regime ``(membership, nodes, node_lines)`` for the table."""
        rules: list[Rule] = []
        packed = []
        for i, regime in enumerate(self.regimes):
            key = f"regimes[{i}].nodes" if regime.nodes is not None else "tolerance"
            with _key(key):
                nodes = self._regime_nodes(regime)
            with _key("curve"):  # R not increasing, or a wrong derivative bound
                regime_rules = self._regime_rules(regime, nodes)
            for rule in regime_rules:
                if rule.speed_band > self.tolerance * (1 + 1e-9):
                    raise _keyed(ParameterError(
                        f"regime {regime.name!r}: rule on [{rule.interval[0]!r}, "
                        f"{rule.interval[1]!r}] m/s has speed band {rule.speed_band!r} m/s, "
                        f"above tolerance {self.tolerance!r} m/s; move or add nodes"
                    ), key)
            node_rule = [0, 0] if len(nodes) == 2 else list(range(len(nodes)))
            node_lines = [
                (
                    regime_rules[k].slope,
                    regime_rules[k].nominal_intercept,
                    regime_rules[k].upper_intercept,
                    regime_rules[k].lower_intercept,
                )
                for k in node_rule
            ]
            packed.append((regime.membership, np.asarray(nodes, dtype=float), node_lines))
            rules.extend(regime_rules)
        return tuple(rules), tuple(packed)

    def _regime_nodes(self, regime: Regime) -> np.ndarray:
        """The regime's rule nodes [m/s]: automatic ones (with a node at ``u = 0`` when
        the regime straddles it, so the nominal passes through ``R(0) = 0``), or its
        own, checked."""
        a, b = self._regime_interval(regime)
        width = min_cell_width(a, b)
        if regime.nodes is None:
            nodes = rule_nodes(self.curve, a, b, self.tolerance, include=(0.0,))
            if np.any(np.diff(nodes) <= 0):
                # unsorted nodes break every lookup
                raise ParameterError(
                    f"regime {regime.name!r}: automatic rule nodes {nodes.tolist()!r} m/s "
                    f"are not increasing (the speed band of R does not grow with the "
                    f"interval here); give the regime explicit nodes or another tolerance"
                )
            return nodes
        nodes = np.asarray(regime.nodes)
        if abs(nodes[0] - a) > 1e-9 * max(1, abs(a)) or abs(nodes[-1] - b) > 1e-9 * max(
            1, abs(b)
        ):
            raise ParameterError(
                f"regime {regime.name!r}: nodes must run from {a!r} to {b!r} m/s "
                f"(its support within the range), got {list(regime.nodes)!r}"
            )
        nodes = nodes.copy()
        nodes[0], nodes[-1] = a, b
        h = np.diff(nodes)
        if np.any(h < width):
            k = int(np.argmin(h))
            raise ParameterError(
                f"regime {regime.name!r}: nodes {float(nodes[k])!r} and "
                f"{float(nodes[k + 1])!r} m/s are {float(h[k])!r} m/s apart, closer than "
                f"{width!r} m/s ({MIN_CELL_FRACTION:g} of the regime's interval [{a!r}, "
                f"{b!r}] m/s); so narrow a cell only loses precision: drop one of them"
            )
        return nodes

    def _regime_rules(self, regime: Regime, nodes: np.ndarray) -> list[Rule]:
        """The regime's rules on ``nodes``, each with its nominal line through the exact
        R at its peak node (``docs/ts_model.md`` §1)."""
        a, b = float(nodes[0]), float(nodes[-1])
        if len(nodes) == 2:  # the whole regime is one rule of weight 1
            lin = linearize(self.curve, a, b)
            # no peak node: the midline, or the line through R(0) = 0 if 0 is inside
            at = 0.0 if a <= 0.0 <= b else None
            return [Rule(regime.name, 0, (a, b), None, regime.membership, lin,
                         *self._nominal(lin, at))]
        out = []
        for k in range(len(nodes)):
            left = float(nodes[max(k - 1, 0)])
            right = float(nodes[min(k + 1, len(nodes) - 1)])
            lin = linearize(self.curve, left, right)
            peak = float(nodes[k])
            out.append(Rule(regime.name, k, (left, right), (left, peak, right),
                            regime.membership, lin, *self._nominal(lin, peak)))
        return out

    def _nominal(self, lin: Linearization, at: float | None) -> tuple[float, float | None]:
        """``(intercept, speed)`` of the nominal line of slope ``lin.slope`` through
        ``(at, R(at))``, held between the supporting lines against rounding; the
        midline for ``at = None``."""
        if at is None:
            return lin.midline_intercept, None
        c = float(self.curve(np.array([at]))[0]) - lin.slope * at
        return min(max(c, lin.lower_intercept), lin.upper_intercept), at

    def _end_slopes(self) -> np.ndarray:
        """Slope [N s/m] of the rule(s) at each end of the range, ``(low, high)``.

        The slope of the rules firing at an end, weighted as the blend weights them;
        positive, since every rule's secant slope is. The blend continues beyond the
        range as a straight line of this slope (nothing is bounded there).
        """
        lo, hi = self.speed_range
        ends = np.array([lo, hi])
        w = np.stack([r.weight(ends) for r in self.rules])  # (rules, 2)
        w = w / w.sum(axis=0)
        return np.array([r.slope for r in self.rules]) @ w

    # -- derived figures ----------------------------------------------------------

    @property
    def total_mass(self) -> float:
        """``mass + added_mass`` [kg], the ``m`` of ``m du/dt = T - R(u)``."""
        return self.mass + self.added_mass

    @property
    def certified(self) -> bool:
        """Whether ``R_lo <= R <= R_hi`` is proven on the whole range, not only at the
        samples of a line search: the curve's :attr:`~fuzzyship.curves.ResistanceCurve.certified`.

        True for power laws, polynomials and tables, for the hull-particular curves
        (:class:`~fuzzyship.hull.HoltropMennen`, :class:`~fuzzyship.hull.Ittc57`, which
        bound their own ``|dR/du|``) and for a
        :class:`~fuzzyship.curves.CallableResistance` given a ``derivative_bound``;
        False for a plain callable, whose lines were checked only where it was sampled.
        """
        return bool(self.curve.certified)

    @property
    def proof_gaps(self) -> tuple[str, ...]:
        """Why no result of this model can have a proved margin, whatever its inputs:
        empty when the curve is :attr:`certified` and every membership is trimf or
        trapmf (the blend's kinks and slopes are then known). A result's own
        :attr:`~fuzzyship.simulate.SimulationResult.rigour` adds what its inputs,
        parameters and steps allow (``docs/margin.md``)."""
        gaps = []
        if not self.certified:
            gaps.append("resistance curve not certified: its supporting lines are checked "
                        "at samples only (wrap it as CallableResistance(curve, domain=..., "
                        "derivative_bound=L) with a bound L [N s/m] on |dR/du|)")
        if not {r.membership.shape for r in self.regimes} <= set(blend.LINEAR_SHAPES):
            gaps.append("memberships other than trimf/trapmf: no proved derivative bounds "
                        "of the blend")
        return tuple(gaps)

    @property
    def worst_band(self) -> float:
        """Largest speed band of any rule [m/s] (<= tolerance)."""
        return max(r.speed_band for r in self.rules)

    @property
    def force_gap(self) -> float:
        """``g = sup(R_hi - R_lo)`` over the range [N].

        ``R_hi - R_lo`` is a convex combination of the rules' force bands, so the
        largest rule band bounds it; this is what the a-priori band uses.
        """
        return max(r.linearization.force_band for r in self.rules)

    @functools.cached_property  # a frozen model: computed once (about 3 ms), on first use
    def contraction_rate(self) -> float:
        """``s`` [N s/m] of the a-priori band (``docs/ts_model.md`` §3).

        The gap ``e = u_hi - u_lo`` obeys ``m de/dt <= g - s e`` with ``s`` the
        infimum of the slope of either blended bound, ``R_lo`` or ``R_hi`` (the larger
        of the two is used). It is evaluated from the analytic derivative on a dense
        grid that includes every node and kink, then reduced by 0.1 % so that the
        band stays on the safe side (a smaller ``s`` gives a wider band). It may be
        <= 0 near zero speed, where the resistance barely changes; the band then grows
        without a limit.
        """
        if len(self.rules) == 1:  # one straight line: its slope, exactly
            return self.rules[0].slope
        lo, hi = self.speed_range
        u = [np.linspace(lo, hi, 20001)]
        eps = 1e-9 * (hi - lo)
        k = self.table.kinks
        # the slope jumps at a kink: probe both one-sided limits, not just the mean
        u += [k, k - eps, k + eps]
        u = np.unique(np.clip(np.concatenate(u), lo, hi))
        s = max(float(np.min(self.resistance_derivative(u, line=line)))
                for line in ("lower_bound", "upper_bound"))
        return s * (1 - 1e-3) if s > 0 else s

    @property
    def a_priori_band(self) -> float:
        """Limit ``g/s`` [m/s] of the blended speed band as t -> inf (``inf`` if s <= 0)."""
        s = self.contraction_rate
        return self.force_gap / s if s > 0 else math.inf

    def band(self, t, t0: float = 0.0):
        """A-priori gap ``u_upper - u_lower`` [m/s] at times ``t`` [s].

        ``g/s * (1 - exp(-s (t - t0) / m))``: eq. (1.17) for the blend
        (``docs/ts_model.md`` §3). Valid for thrust that does not grow with speed (open loop, a
        propeller, a speed controller that cuts thrust as speed rises).

        Parameters
        ----------
        t : float or array_like
            Times [s], each >= ``t0``.
        t0 : float
            Time [s] at which both bounds start from the same speed.
        """
        with np.errstate(over="ignore"):  # s < 0: the band grows without limit, inf is right
            return exponential_band(t, self.force_gap, self.contraction_rate, t0,
                                    self.total_mass)

    def band_above(self, u, uncertainty=None):
        """Steady a-priori band [m/s] for trajectories that stay at speeds ``>= u``.

        A bound on ``u_upper - u_lower`` once the bounds have settled, for every pair
        of bounds whose lower speed stays at or above ``u`` [m/s] (and both inside the
        range), under a net force ``F(t, u)`` that is the same for every ship of the
        family and does not grow with speed. ``docs/band.md`` derives it; without a
        current (which shifts the speeds the lines are taken at, see there) it is

            band_above(u) = min( sup_{y >= u} min(G(y) / S(y), hi - y),  g(u) / s(u) )

        ``G(y)`` is the force gap between the two worst-case lines at the lower
        speed ``y`` (``R_hi - R_lo`` without uncertainty), ``S(y)`` the smallest slope
        of the upper speed's resistance line on ``[y, hi]``, ``hi - y`` the room left
        for a valid upper bound, and ``g(u)/s(u)`` the largest gap on ``[u, hi]`` over
        the smallest slope there (the form of :attr:`a_priori_band`, which is that
        figure for the whole range; so ``band_above(lo) <= a_priori_band``). Away
        from zero speed the first term is close to the speed band of the rules, while
        :attr:`a_priori_band` is dominated by the small slope of R near rest.

        Parameters
        ----------
        u : float or array_like
            Speeds [m/s] inside :attr:`speed_range`.
        uncertainty : Uncertainty or mapping, optional
            Interval parameters (default: :attr:`uncertainty`, like :meth:`simulate`;
            pass ``{}`` for the model alone). The band is then that of the worst-case
            lines of ``docs/uncertainty.md``: the resistance factor, the current and
            the disturbance force widen it. The mass does not change a steady band,
            and the wake fraction and thrust deduction act only on a thrust computed
            from a shaft speed, which this band does not cover (``docs/band.md`` §5).

        Returns
        -------
        float or ndarray
            Shaped like ``u``. Where the slope of the bounds is not positive only the
            room ``hi - y`` left for the upper bound limits the width, so that is the
            band there.

        Notes
        -----
        *Steady* means the force has become constant: each bound then tends to its
        equilibrium, whatever the mass. Without a mass interval the limit superior of
        the width is at most this band for any such force, constant or not
        (``docs/band.md`` §3). Like :attr:`contraction_rate` the slopes come from the
        analytic derivative on a dense grid with every kink, reduced by 0.1 %, and
        the gaps are raised by 0.1 % (not for a single rule, whose lines are straight).
        With ``c_lo < 0`` no lower bound stays valid above ``hi + c_lo``; a ``u`` there
        is given the band at ``hi + c_lo``.
        """
        if uncertainty is None:
            unc = self.uncertainty
        else:
            unc = Uncertainty.from_mapping(uncertainty)
            unc.check(self, u)  # speeds at or above u: a current may not reverse them
        speeds = self.check_speed(u)
        key = _band_key(unc)
        cache = self.__dict__.setdefault("_band_profiles", {})
        profile = cache.get(key)
        if profile is None:
            if len(cache) >= 16:
                cache.clear()
            profile = cache[key] = self._band_profile(*key)
        out = profile(speeds)
        return float(out) if np.ndim(u) == 0 else out

    def _band_profile(self, k_lo, k_hi, c_lo, c_hi, d_gap):
        """The band of :meth:`band_above` as a function of ``u`` (docs/band.md §4)."""
        lo, hi = self.speed_range
        table = self.table
        eps = 1e-9 * (hi - lo)
        knots = np.concatenate([[lo, hi], table.kinks])
        # the resistance lines of the lower and the upper speed bound
        r_hi, r_lo = blend.LOWER, blend.UPPER
        # one rule: straight lines, whose slopes and extreme gaps the grid finds exactly
        safety = 0.0 if len(self.rules) == 1 else _BAND_SAFETY

        def grid(a, b, shifts):
            pts = [np.linspace(a, b, _BAND_POINTS)]
            for shift in shifts:  # both one-sided limits at every kink of every line used
                pts += [knots + shift, knots + shift - eps, knots + shift + eps]
            g = np.unique(np.concatenate(pts))
            return g[(g >= a) & (g <= b)]

        def slope_suffix_inf(v, line, k_pos, k_neg):
            # exact pointwise slope of K(R_line(v)): K has slope k_pos for R >= 0 and
            # k_neg below; the inf over [v_i, end] of it, for each grid point v_i
            value, slope = blend.evaluate(table, v, line, slope=True)
            sigma = slope * np.where(value >= 0.0, k_pos, k_neg)
            inf = np.minimum.accumulate(sigma[::-1])[::-1]
            return np.where(inf > 0.0, inf * (1.0 - safety), inf)

        # lower speed y (grid x): the gap G between the worst-case lines at equal speed
        x = grid(lo + c_lo, hi + c_hi, (c_lo, c_hi))
        big_x = blend.evaluate(table, x - c_lo, r_hi)  # the lower speed's line
        small_x = blend.evaluate(table, x - c_hi, r_lo)  # the upper speed's line
        gap = (np.maximum(k_hi * big_x, k_lo * big_x) - np.minimum(k_lo * small_x,
                                                                     k_hi * small_x) + d_gap)
        gap = np.maximum(gap, 0.0) * (1.0 + safety)
        if (k_lo, k_hi, c_lo, c_hi, d_gap) == _band_key(None):
            # the model alone: R_hi - R_lo never exceeds the largest rule band
            gap = np.minimum(gap, self.force_gap)
        # S(y): slope of K_hi(R_lo(v)) on [y - c_hi, hi] (the upper speed's line)
        v = grid(lo + c_lo - c_hi, hi, (0.0,))
        s_upper = slope_suffix_inf(v, r_lo, k_lo, k_hi)
        s_at_x = s_upper[np.searchsorted(v, x - c_hi, side="right") - 1]
        # a cell [x_i, x_i+1] is bounded by its larger end gap over the slope at x_i
        # (S does not decrease with y)
        g_cell = np.append(np.maximum(gap[:-1], gap[1:]), gap[-1])
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(s_at_x > 0.0, g_cell / s_at_x, math.inf)
        # a valid upper bound stays below hi + c_hi, so the width never exceeds
        # hi + c_hi - y (docs/band.md §3)
        ratio = np.minimum(ratio, hi + c_hi - x)
        ratio[x > hi + c_lo] = 0.0  # no lower bound is valid there
        local = np.maximum.accumulate(ratio[::-1])[::-1]
        gap_sup = np.maximum.accumulate(gap[::-1])[::-1]
        # the other decomposition: the slope of K_lo(R_hi(v)) on [u - c_lo, hi + c_hi - c_lo]
        w = grid(lo, hi + c_hi - c_lo, (0.0,))
        s_lower = slope_suffix_inf(w, r_hi, k_hi, k_lo)
        top = hi + c_lo

        def band(u):
            u_eff = np.clip(u, lo + c_lo, top)
            i = np.searchsorted(x, u_eff, side="right") - 1
            s = s_lower[np.searchsorted(w, u_eff - c_lo, side="right") - 1]
            with np.errstate(divide="ignore", invalid="ignore"):
                other = np.where(s > 0.0, gap_sup[i] / s, math.inf)
            # e <= hi + c_hi - y <= hi + c_hi - u: the room, exactly (the grid's is a cell wider)
            return np.minimum(np.minimum(local[i], other), hi + c_hi - u_eff)

        return band

    # -- evaluation ---------------------------------------------------------------

    def check_speed(self, u, name: str = "u") -> np.ndarray:
        """``u`` [m/s] as a float array, refused unless finite and inside the range.

        Parameters
        ----------
        u : float or array_like
            Speeds [m/s].
        name : str
            The argument's name, for the error messages.

        Raises
        ------
        ParameterError
            For NaN, inf or a non-number.
        DomainError
            For a speed outside :attr:`speed_range`, naming the first such value.
        """
        u = check_finite(name, u)
        lo, hi = self.speed_range
        if np.any((u < lo) | (u > hi)):
            bad = float(u[(u < lo) | (u > hi)].ravel()[0])
            raise DomainError(
                f"{name} = {bad!r} m/s is outside the model's speed_range [{lo!r}, {hi!r}] m/s"
            )
        return u

    def firing_strengths(self, u) -> np.ndarray:
        """Regime memberships ``mu_r(u)`` [-] at speeds ``u`` [m/s], shape
        ``(n_regimes, *u.shape)``."""
        u = check_real("u", u)
        return np.stack([r.membership(u) for r in self.regimes])

    def regime_weights(self, u) -> np.ndarray:
        """Normalised regime weights [-] at speeds ``u`` [m/s], shape
        ``(n_regimes, *u.shape)``; they sum to 1."""
        u = self.check_speed(u)
        mu = self.firing_strengths(u)
        return mu / mu.sum(axis=0)

    def rule_weights(self, u) -> np.ndarray:
        """Normalised rule weights [-] at speeds ``u`` [m/s], shape ``(n_rules, *u.shape)``;
        they sum to 1."""
        u = self.check_speed(u)
        w = np.stack([r.weight(u) for r in self.rules])
        return w / w.sum(axis=0)

    def resistance(self, u):
        """Nominal Takagi-Sugeno resistance [N] at speeds ``u`` [m/s] in the range (a
        float for a plain float, as :meth:`step` and :meth:`derivative` return)."""
        return _as_given(u, blend.evaluate(self.table, self.check_speed(u), blend.NOMINAL))

    def resistance_bounds(self, u):
        """``(lower, upper)`` *resistance* [N]: ``lower <= R(u) <= upper`` on the range.

        These are resistance levels, not speeds: the lower resistance is the line
        ``'upper_bound'`` (it gives the upper speed bound), the upper resistance the line
        ``'lower_bound'``.

        Parameters
        ----------
        u : float or array_like
            Speeds [m/s] inside the speed range, any shape.
        """
        v = self.check_speed(u)
        return (_as_given(u, blend.evaluate(self.table, v, blend.UPPER)),
                _as_given(u, blend.evaluate(self.table, v, blend.LOWER)))

    def resistance_derivative(self, u, line: str = "nominal"):
        """Analytic dR/du [N s/m] of a blended line.

        Parameters
        ----------
        u : float or array_like
            Speeds [m/s], any shape.
        line : {'nominal', 'lower_bound', 'upper_bound'}
            The blended line, by the speed bound it gives (:data:`LINES`); the
            deprecated ``'upper'``/``'lower'`` name the resistance lines.
        """
        li = blend.line_index(line)
        return _as_given(u, blend.evaluate(self.table, self.check_speed(u), li, slope=True)[1])

    def _thrust_value(self, thrust, t, u):
        check_finite("t", t)
        if callable(thrust):
            value = check_finite(f"thrust(t, u) at t = {t!r} s", thrust(t, u))
        else:
            value = check_finite("thrust", thrust)
        try:
            np.broadcast_shapes(value.shape, np.shape(u))
        except ValueError:
            raise ParameterError(
                f"thrust of shape {value.shape} does not match u of shape {np.shape(u)}: "
                "give one thrust, or one per speed"
            ) from None
        return value

    def derivative(self, t, u, thrust, line: str = "nominal", *, disturbance=0.0,
                   current=None):
        """``du/dt = (T + d - R_line(u - c))/m`` [m/s^2].

        Parameters
        ----------
        t : float
            Time [s] (passed to a callable thrust).
        u : float or array_like
            Speed [m/s]; ``u - current`` must be inside the speed range.
        thrust : float, array_like or callable ``f(t, u)``
            Net surge force [N]. For a propeller at shaft speed ``n`` [rev/s], pass
            ``propeller.net_thrust(u - current, n)``: its inflow is the speed through
            the water too, as :func:`~fuzzyship.simulate.simulate` and
            :func:`~fuzzyship.mpc.to_casadi` take it.
        line : {'nominal', 'lower_bound', 'upper_bound'}
            Which blended line, by the speed bound it gives: ``'lower_bound'`` is the
            upper resistance line (more resistance, the lower speed). The deprecated
            ``'upper'``/``'lower'`` name the resistance lines.
        disturbance : float or array_like, optional
            Known extra force on the hull [N] (wind, waves), added to the thrust;
            default 0. The quantity :attr:`Uncertainty.disturbance_force` bounds.
        current : float or array_like, optional
            Known water speed along the ship [m/s]: R acts on the speed through the
            water ``u - current``. The quantity :attr:`Uncertainty.current` bounds.
            Default None, no current.

        Notes
        -----
        Plain-float ``u``, ``thrust``, ``disturbance`` and ``current`` take a pure-Python
        path (no numpy), for use inside control loops. Without ``disturbance`` and
        ``current`` the result is the same, bit for bit, as ``(T - R_line(u))/m``.
        """
        li = _LINE_INDEX.get(line) if type(line) is str else None
        if li is None:
            li = blend.line_index(line)  # a deprecated name (warns), or an error
        if (type(u) in _SCALARS and type(thrust) in _SCALARS and type(disturbance) in _SCALARS
                and (current is None or type(current) in _SCALARS)):
            c = 0.0 if current is None else current
            self._check_scalar(u, thrust, disturbance, c)
            table = self.table
            value = blend.blend_eval(table.data, table.index, li, float(u - c))[0]
            if disturbance:
                thrust = thrust + disturbance
            return (thrust - value) / self.total_mass
        d = check_finite("disturbance", disturbance)
        if current is None:
            u = water = self.check_speed(u)
        else:
            u = check_finite("u", u)
            water = self.check_speed(u - check_finite("current", current), "u - current")
        force = self._thrust_value(thrust, t, u)
        if d.ndim or d != 0.0:
            force = force + d
        return (force - blend.evaluate(self.table, water, li)) / self.total_mass

    def _check_scalar(self, u: float, thrust: float, disturbance: float = 0.0,
                      current: float = 0.0) -> None:
        if not (_finite(u) and _finite(thrust)):
            raise ParameterError(f"u and thrust must be finite floats, got u={brief_repr(u)}, "
                                 f"thrust={brief_repr(thrust)}")
        if not (_finite(disturbance) and _finite(current)):
            raise ParameterError(
                "disturbance and current must be finite, got "
                f"disturbance={brief_repr(disturbance)} N, current={brief_repr(current)} m/s"
            )
        lo, hi = self.speed_range
        if not lo <= u - current <= hi:
            if current:
                raise DomainError(
                    f"u - current = {float(u - current)!r} m/s (the speed through the water; "
                    f"u = {float(u)!r}, current = {float(current)!r} m/s) is outside the "
                    f"model's speed_range [{lo!r}, {hi!r}] m/s"
                )
            raise DomainError(
                f"u = {float(u)!r} m/s is outside the model's speed_range [{lo!r}, {hi!r}] m/s"
            )

    # -- plant interface ----------------------------------------------------------

    def step(self, u, thrust, dt: float, line="nominal", *, on_exit: str = "raise",
             disturbance=0.0, current=None):
        """Advance speed ``u`` [m/s] by ``dt`` [s] under constant ``thrust`` [N].

        Side-effect free and vectorised over ``u``, ``thrust``, ``line``, ``disturbance``
        and ``current`` (broadcast together). It is one run of :mod:`fuzzyship.engine`'s
        adaptive Dormand-Prince 5(4) from 0 to ``dt`` (rtol
        :data:`fuzzyship.simulate.RTOL`), so any ``dt`` costs only the steps the
        dynamics need, and a step agrees with :func:`fuzzyship.simulate` at that time.
        It steps the model itself: :attr:`uncertainty` is for :meth:`simulate` (whose
        nominal, under intervals, is the ship at their midpoints, so the two differ).

        Parameters
        ----------
        u : float or array_like
            Speed at the start [m/s]; ``u - current`` must be inside the speed range.
        thrust : float or array_like
            Net surge force [N], constant over the step.
        dt : float
            Step length [s], finite and > 0.
        line : str or array_like of str
            The blended line, by the speed bound it gives: ``'nominal'``,
            ``'lower_bound'`` or ``'upper_bound'`` (:data:`LINES`; the deprecated
            ``'upper'``/``'lower'`` name the resistance lines). An array of names is
            broadcast like the other inputs, so one call can step all three lines of
            many scenarios: ``step(np.stack([u_nom, u_low, u_up]), thrust, dt,
            line=[["nominal"], ["lower_bound"], ["upper_bound"]])`` for arrays of shape
            ``(n,)``.
        on_exit : {'raise', 'clip', 'warn'}
            What to do when the speed leaves the range within the step (where no line
            bounds R; the blend beyond it is only an extrapolation): raise a
            :class:`~fuzzyship.errors.DomainError` naming the start speed, thrust,
            ``dt``, the time within the step at which it left and the range
            (default); return the speed held at the range's end it crossed
            (``'clip'``); or do that and emit a
            :class:`~fuzzyship.errors.DomainWarning` (``'warn'``).
            :func:`~fuzzyship.simulate.simulate` holds its trajectories the same way.
        disturbance : float or array_like, optional
            Known extra force on the hull [N], constant over the step, added to the
            thrust (default 0; :attr:`Uncertainty.disturbance_force` bounds it).
        current : float or array_like, optional
            Known water speed along the ship [m/s], constant over the step: R acts on
            ``u - current``, and the range applies to that speed through the water
            (default None, no current; :attr:`Uncertainty.current` bounds it).

        Returns
        -------
        float or ndarray
            The speed [m/s] after ``dt``: a float for real scalar inputs (numpy's
            too), else of the broadcast shape. It always satisfies
            ``lo <= speed - current <= hi``: a final speed within the engine's tolerance
            (1e-12 of the range) of an end is returned at that end. A bound's line
            (``'lower_bound'``, ``'upper_bound'``) comes back moved outward by its
            numerical margin, :data:`fuzzyship.engine.MARGIN_SAFETY` times the step's
            error estimates (1e-15 to 2e-13 m/s a step at ``dt = 1 s`` for the
            container ship), so that a bound stepped from its own previous value keeps
            enclosing the true ship where the line meets R (unwidened, a linear R's
            bounds were up to 9e-10 m/s on the wrong side over 200 steps).

        Raises
        ------
        DomainError
            ``u - current`` outside the range at the start; with ``on_exit='raise'``,
            a speed that leaves it within the step.
        ParameterError
            Bad ``dt``, ``line``, ``on_exit`` or non-finite inputs.

        Notes
        -----
        With constant thrust, disturbance and current over the step the ODE is
        scalar and autonomous, ``u' = f(u)`` with ``f`` continuous, so its solution is
        monotone in time: once it has left the range it does not come back within the
        step. Clipping the final speed to the crossed end therefore equals holding the
        speed at that end from the exit time on, which is the projected (saturated)
        dynamics. Any ``dt`` is cheap: once the speed brackets an equilibrium (it can
        never leave ``u +- d``, ``d`` ten times the tolerance), the settled speed is
        returned (:func:`fuzzyship.engine.step_one`). Plain floats skip numpy, for use
        inside control loops; arrays of
        :data:`fuzzyship.engine.PARALLEL_STEP_MIN` elements or more are stepped in
        parallel (:func:`fuzzyship.engine.step_many_parallel`).
        """
        # the default, by identity first: the full test costs a control loop's step
        if on_exit is not _RAISE and (type(on_exit) is not str or on_exit not in _EXIT_MODES):
            raise ParameterError(f"on_exit must be one of {_EXIT_MODES}, got {on_exit!r}")
        scalars = _SCALARS
        plain = (type(u) in scalars and type(thrust) in scalars and type(dt) in scalars
                 and type(line) is str and type(disturbance) in scalars
                 and (current is None or type(current) in scalars))
        if not plain:
            # other real scalars (numpy's float32 and ints, Fraction, a str subclass)
            # go the same way as floats, and get a float back
            floats = _as_plain_scalars(u, thrust, dt, line, disturbance, current)
            if floats is not None:
                u, thrust, dt, line, disturbance, current = floats
                plain = True
        if plain:
            # plain floats: no numpy on the way in or out, and the kernel's fixed
            # arguments looked up once per model (_scalar_kernel_args)
            li = 0 if line is _NOMINAL else _LINE_INDEX.get(line)  # the default, at once
            if li is None:
                li = blend.line_index(line)  # a deprecated name (warns), or an error
                line = LINES[li]
            if not 0.0 < dt < _INF:
                raise ParameterError(f"dt must be finite and > 0, got {dt!r}")
            c = 0.0 if current is None else current
            data, index, rows, first, atol, lo, hi, one_step = self._scalar_kernel_args
            try:
                # 1.0 * x: a float for the kernel (an int would be another signature)
                force = 1.0 * thrust
                start = 1.0 * u
                extra = 1.0 * disturbance
                # x - x == 0 only for a finite x; a NaN or infinite speed fails the
                # range test
                ok = (force - force == 0.0 and extra - extra == 0.0
                      and lo <= start - c <= hi)
            except OverflowError:  # an int beyond the floats
                ok = False
            if not ok:
                self._check_scalar(u, thrust, disturbance, c)  # raises, saying why
            row = rows[li]
            if disturbance or c:
                row = known_forcing_rows(row, float(disturbance), float(c))
                lo, hi = lo + c, hi + c
                one_step = engine.one_step  # another row: numba's dispatch checks it
            try:
                dt = 1.0 * dt
            except OverflowError:  # an int beyond the floats
                raise ParameterError(f"dt must be finite and > 0, got {brief_repr(dt)}") from None
            # one integration step covers most control-loop steps (engine.one_step)
            speed = one_step(data, index, li, row, force, dt, first, _RTOL, atol, start,
                             _NO_FORCE)
            if speed == speed:  # one step, in the range
                return speed
            speed, status, t_exit, _ = engine.step_one(
                data, index, li, row, force, dt, first if first < dt else dt,
                _RTOL, atol, _MAX_STEPS, start, _NO_FORCE)
            if status:
                raise ParameterError(self._unfinished(dt, status, li, speed - c))
            if t_exit != math.inf:
                self._step_exit(on_exit, "", u, thrust, dt, line, disturbance, c, t_exit, 3)
            return lo if speed < lo else hi if speed > hi else speed
        return self._step_array(u, thrust, dt, line, on_exit, disturbance, current)

    def step_shaft_speed(self, u, shaft_speed, dt: float, line="nominal", *,
                         on_exit: str = "raise"):
        """Advance speed ``u`` [m/s] by ``dt`` [s] under a constant ``shaft_speed``.

        The shaft-speed counterpart of :meth:`step`: the propeller's net thrust
        ``propeller.net_thrust(u, n)`` acts at the line's own speed all through the step,
        inside the engine, as :func:`~fuzzyship.simulate.simulate` runs it (holding the
        thrust of the step's start instead gave 7.68 against 7.56 m/s over 20 s). So a
        bound stepped from its own previous value, ``line='lower_bound'`` or
        ``'upper_bound'``, keeps enclosing the true ship at that shaft speed
        (comparison principle; the bound is widened by its margin, as :meth:`step`
        widens it). Like :meth:`step` it
        steps the model itself: :attr:`uncertainty` is left out (its family's bounds,
        each at its worst case, come from :meth:`simulate` or
        :func:`fuzzyship.envs.step_speeds`). The nominal on plain numbers takes one
        compiled step where one covers ``dt`` (:func:`fuzzyship.engine.one_shaft_step`,
        the same speed to the bit): 1.3 us a call against :meth:`step`'s 1.0 us
        (container ship, ``dt = 1 s``, 2-core EPYC); a longer step runs the compiled
        trajectory alone (:func:`fuzzyship.engine.step_shaft_one`). Bounds, arrays,
        exits and failures run the engine's general path, about 70 us a scalar call.

        Parameters
        ----------
        u : float or array_like
            Speed at the start [m/s], inside the speed range.
        shaft_speed : float or array_like
            Shaft speed [rev/s], constant over the step, within the propeller's
            ``max_shaft_speed``.
        dt : float
            Step length [s], finite and > 0.
        line : str or sequence of str
            ``'nominal'``, ``'lower_bound'`` or ``'upper_bound'``, broadcast like ``u``
            and ``shaft_speed`` (:meth:`step`).
        on_exit : {'raise', 'clip', 'warn'}
            As for :meth:`step`: a speed that leaves the range within the step raises a
            :class:`~fuzzyship.errors.DomainError`, or is held at the end it crossed
            (``'warn'`` with a :class:`~fuzzyship.errors.DomainWarning`).

        Returns
        -------
        float or ndarray
            The speed [m/s] after ``dt``, of the broadcast shape (a float for scalars).

        Raises
        ------
        ParameterError
            No propeller, bad ``dt``, ``line`` or ``on_exit``, non-finite inputs.
        DomainError
            ``u`` outside the range, a shaft speed beyond ``max_shaft_speed``, or (with
            ``on_exit='raise'``) a speed that leaves the range within the step.
        """
        if self.propeller is None:
            raise ParameterError(f"model {self.name!r} has no propeller, so it cannot take a "
                                 "shaft speed; step it with a thrust (step)")
        if type(on_exit) is not str or on_exit not in _EXIT_MODES:
            raise ParameterError(f"on_exit must be one of {_EXIT_MODES}, got {on_exit!r}")
        scalars = _SCALARS
        if (type(u) in scalars and type(shaft_speed) in scalars and type(dt) in scalars
                and (line is _NOMINAL or type(line) is str and line == "nominal")):
            # the nominal on plain numbers, as a control loop steps it: one compiled
            # step when it covers dt (engine.one_shaft_step), else the compiled
            # trajectory alone (engine.step_shaft_one), else the general path
            args = self._shaft_kernel_args
            if args is not None:
                data, index, row, params, first, atol, lo, hi, n_max, one_shaft_step = args
                try:
                    start, n, dt_ = 1.0 * u, 1.0 * shaft_speed, 1.0 * dt
                except (OverflowError, TypeError):
                    pass  # the general path says why
                else:
                    # a NaN fails each test; the general path names what is wrong
                    if lo <= start <= hi and -n_max <= n <= n_max and 0.0 < dt_ < _INF:
                        speed = one_shaft_step(data, index, row, params, n, dt_, first,
                                               _RTOL, atol, start, _NO_FORCE)
                        if speed == speed:  # one step, in the range
                            return speed
                        # more steps, on the compiled trajectory alone: unless it fails or
                        # leaves the range, which the general path reports as on_exit says
                        speed, status, t_exit, _ = engine.step_shaft_one(
                            data, index, row, params, n, dt_, first if first < dt_ else dt_,
                            _RTOL, atol, _MAX_STEPS, start, _NO_FORCE)
                        # (in the range itself: the general path reports a final
                        # speed past an end, within rounding or not, as an exit)
                        if not status and t_exit == _INF and lo <= speed <= hi:
                            return speed
        return self._step_shaft_speed(u, shaft_speed, dt, line, on_exit)

    @functools.cached_property
    def _shaft_kernel_args(self):
        """:meth:`step_shaft_speed`'s fixed arguments of
        :func:`fuzzyship.engine.one_shaft_step` for the nominal line, with the compiled
        function for their types (:func:`fuzzyship.engine.compiled_for`) and the
        propeller's largest shaft speed; None without a propeller whose thrust the
        engine computes (then the general path refuses it, saying why). Read once: the
        model and its propeller are frozen (one changed by ``object.__setattr__``
        keeps the values read here)."""
        prop = self.propeller
        if prop is None or not engine_computes_its_thrust(prop):
            return None
        table = self.table
        lo, hi = self.speed_range
        row = self._own_rows[0]
        params = np.array(prop.kernel_params, dtype=np.float64, order="C")
        args = (table.data, table.index, row, params, 0.0, 1.0, self.first_step, _RTOL,
                self.atol, float(lo), _NO_FORCE)
        one_shaft_step = engine.compiled_for(engine.one_shaft_step, args)
        n_max = shaft_speed_limit(prop.max_shaft_speed)  # the general path's, slack in
        return (table.data, table.index, row, params, self.first_step, self.atol,
                float(lo), float(hi), n_max, one_shaft_step)

    def _step_shaft_speed(self, u, shaft_speed, dt, line, on_exit):
        """:meth:`step_shaft_speed` on the engine's general path, every line and shape."""
        from .programme import as_drive
        from .simulate import step_line

        dt = check_positive("dt", dt)
        scalar = all(np.ndim(x) == 0 for x in (u, shaft_speed, line))
        speeds = self.check_speed(u, "u")
        n = check_finite("shaft_speed", shaft_speed)
        lines = blend.line_indices(line)
        try:
            speeds, n, lines = np.broadcast_arrays(speeds, n, lines)
        except ValueError:
            raise ParameterError(
                f"u, shaft_speed and line must broadcast together, got shapes "
                f"{np.shape(speeds)}, {np.shape(n)} and {np.shape(lines)}") from None
        flat_u, flat_n, flat_k = (np.ravel(a) for a in (speeds, n, lines))
        out = np.empty(flat_u.size)
        t = np.array([0.0, dt])
        lo, hi = self.speed_range
        for k in np.unique(flat_k):
            members = np.flatnonzero(flat_k == k)
            column = flat_n[members].reshape(-1, 1)  # one constant per scenario
            drive = as_drive(self, None, column, t, members.size)
            # the model itself, as step steps it: its uncertainty is for simulate; a
            # bound comes back widened by its margin, as step widens it
            final, left, res = step_line(self, drive, dt, flat_u[members], int(k),
                                         self._own_table)
            if np.any(left) and on_exit != "clip":
                j = int(np.argmax(left))
                i = members[j]
                message = (
                    f"step left the model's speed_range [{lo!r}, {hi!r}] m/s: from u = "
                    f"{float(flat_u[i])!r} m/s at shaft speed {float(flat_n[i])!r} rev/s "
                    f"(line {LINES[int(k)]!r}), at t = "
                    f"{float(res[j, engine.RESULT_FIELDS.index('exit_time')]):.9g} s into "
                    f"the step of dt = {dt!r} s; beyond the range no line bounds R. Pass "
                    "on_exit='clip' to hold the speed at the range's end")
                if on_exit == "raise":
                    raise DomainError(message)
                warnings.warn(message, DomainWarning, stacklevel=3)
            out[members] = np.clip(final, lo, hi)
        out = out.reshape(speeds.shape)
        return float(out) if scalar else out

    def _unfinished(self, dt, status: int, line: int, water_speed: float) -> str:
        """Why a step did not finish: a jump of the line where it stopped (a membership
        ramp of zero width), or the engine's status."""
        note = blend.jump_note(self.table, line, water_speed)
        if note:
            return f"step of dt = {dt!r} s did not finish: {note}"
        return (f"step of dt = {dt!r} s did not finish ({engine.STATUS[status]}); check the "
                "mass and the thrust")

    def _step_array(self, u, thrust, dt, line, on_exit, disturbance, current):
        """:meth:`step` for arrays: one engine call for every element."""
        lines = blend.line_indices(line)
        dt = check_positive("dt", dt)
        u = check_finite("u", u) if current is not None else self.check_speed(u)
        thrust = check_finite("thrust", thrust)
        forced = current is not None or not (type(disturbance) in _SCALARS and disturbance == 0)
        if forced:
            d = check_finite("disturbance", disturbance)
            c = np.zeros(()) if current is None else check_finite("current", current)
        else:
            d = c = _ZERO
        try:
            shape = np.broadcast_shapes(u.shape, thrust.shape, lines.shape, d.shape, c.shape)
        except ValueError:
            raise ParameterError(
                f"u, thrust, line, disturbance and current must broadcast together, got shapes "
                f"{u.shape}, {thrust.shape}, {lines.shape}, {d.shape} and {c.shape}"
            ) from None
        if current is not None:
            self.check_speed(u - c, "u - current")
        n = math.prod(shape)

        def flat(x, dtype=float):
            # writable, C-contiguous copies: the one compiled signature of the kernels
            if x.size == 1:
                return np.array(x, dtype=dtype).reshape(1)
            return np.array(np.broadcast_to(x, shape), dtype=dtype, order="C").reshape(-1)

        rows = self._own_table
        per_element = c.size > 1 or d.size > 1
        if forced:
            # (1 or n, 3 lines, fields): the known forcing shifts every line's row
            rows = known_forcing_rows(
                rows, flat(d)[:, None] if per_element else float(d.reshape(-1)[0]),
                flat(c)[:, None] if per_element else float(c.reshape(-1)[0]))
        u_flat = np.array(np.broadcast_to(u, shape), dtype=float, order="C").reshape(-1)
        out = np.empty(n)
        exit_time = np.empty(n)
        status = np.zeros(n, dtype=np.int64)
        kernel = engine.step_many_parallel if n >= engine.PARALLEL_STEP_MIN else engine.step_many
        table = self.table
        left = failed = 0
        if n:
            # out comes back clipped to each line's range (u - current in speed_range)
            left, failed = kernel(
                table.data, table.index, flat(lines, np.int64), rows,
                flat(thrust), dt, min(self.first_step, dt), engine.RTOL, self.atol,
                engine.MAX_STEPS, u_flat, out, exit_time, status, engine.no_user_force)
        if failed:
            i = int(np.flatnonzero(status)[0])
            line_i = int(np.broadcast_to(lines, shape).reshape(-1)[i])
            shift = float(rows[0 if rows.shape[0] == 1 else i, line_i, engine.U_SHIFT])
            raise ParameterError(self._unfinished(dt, int(status[i]), line_i,
                                                  float(out[i]) - shift))
        if left and on_exit != "clip":
            i = int(np.flatnonzero(exit_time < math.inf)[0])
            at = np.unravel_index(i, shape)

            def pick(x):
                return float(np.broadcast_to(x, shape)[at])

            where = (f"{left} of {n} elements left it; the first, at index "
                     f"{tuple(int(k) for k in at)}, ")
            self._step_exit(on_exit, where, pick(u), pick(thrust), dt,
                            LINES[int(np.broadcast_to(lines, shape)[at])], pick(d), pick(c),
                            float(exit_time[i]), 4)
        return out.reshape(shape)

    def _step_exit(self, on_exit, where, u, thrust, dt, line, disturbance, current, t_exit,
                   stacklevel) -> None:
        """Raise or warn for a step that left the range (``on_exit``); 'clip' is silent.

        ``t_exit`` [s] is the engine's estimate of the exit time, interpolated within
        its integration step; the message gives the crossing time refined by a root
        search on the step's own solution. ``stacklevel`` points the warning at the
        caller of :meth:`step`.
        """
        if on_exit == "clip":
            return
        lo, hi = self.speed_range
        # the solution is monotone over the step: it leaves where the start's rate points
        rate = self.derivative(0.0, u, thrust, line, disturbance=disturbance,
                               current=current if current else None)
        end = hi if rate > 0 else lo
        when = self._crossing_time(u, thrust, dt, line, disturbance, current, end + current,
                                   t_exit)
        forcing = ""
        if disturbance:
            forcing += f", disturbance = {disturbance!r} N"
        if current:
            forcing += f", current = {current!r} m/s"
        what = "the speed through the water u - current" if current else "the speed"
        message = (
            f"step left the model's speed_range [{lo!r}, {hi!r}] m/s: {where}from "
            f"u = {u!r} m/s under thrust = {thrust!r} N{forcing} (line {line!r}), {what} "
            f"reached {end!r} m/s at t = {when:.9g} s into the step of dt = {dt!r} s, and "
            "beyond the range no line bounds R. Pass on_exit='clip' to hold the speed at "
            "the range's end from then on (on_exit='warn' does so with a DomainWarning), "
            "or use a smaller thrust or dt"
        )
        if on_exit == "raise":
            raise DomainError(message)
        warnings.warn(message, DomainWarning, stacklevel=stacklevel)

    def _crossing_time(self, u, thrust, dt, line, disturbance, current, edge, estimate):
        """Time [s] within a step at which its speed reaches ``edge`` [m/s] (ground speed).

        The step's solution is monotone, so ``tau -> u(tau) - edge`` has one sign change
        on ``[0, dt]``; it is found by Brent's method on the engine's own solution, each
        trial one :func:`fuzzyship.engine.step_one` (only on the error path).
        ``estimate`` is returned if the bracket fails (it cannot, but never hide the
        exit behind a search error).
        """
        li = _LINE_INDEX[line]
        row = self._own_rows[li]
        if disturbance or current:
            row = known_forcing_rows(row, float(disturbance), float(current))
        table = self.table

        def gap(tau):
            if tau <= 0.0:
                return float(u) - edge
            speed = engine.step_one(table.data, table.index, li, row,
                                    1.0 * thrust, 1.0 * tau, min(self.first_step, tau),
                                    engine.RTOL, self.atol, engine.MAX_STEPS, 1.0 * u,
                                    engine.no_user_force)[0]
            return speed - edge

        try:
            return float(optimize.brentq(gap, 0.0, float(dt), xtol=1e-12 * float(dt)))
        except ValueError:
            return float(estimate)

    @functools.cached_property
    def _own_table(self) -> np.ndarray:
        """The model's own parameter rows, ``(1, 3 lines, engine.U_FIELDS)``."""
        return np.array(line_rows(self), dtype=float, order="C")

    @functools.cached_property
    def _own_rows(self) -> tuple:
        """The engine's parameter row of each line for the model itself (no intervals)."""
        rows = line_rows(self)[0]
        # one dtype, dimension and layout: step's compiled one_step takes each of them
        return tuple(np.array(r, dtype=np.float64, order="C") for r in rows)

    def __getstate__(self) -> dict:
        """The state to pickle, without :attr:`_scalar_kernel_args` and
        :attr:`_shaft_kernel_args`: their compiled functions do not pickle, and a model
        rebuilds them on its first step."""
        state = dict(self.__dict__)
        state.pop("_scalar_kernel_args", None)
        state.pop("_shaft_kernel_args", None)
        return state

    @functools.cached_property
    def _scalar_kernel_args(self) -> tuple:
        """What :meth:`step` on plain floats passes to the engine unchanged on every call:
        the blend table's arrays, the lines' parameter rows, the first trial step, the
        absolute tolerance and the speed range; and :func:`fuzzyship.engine.one_step`
        compiled for these arguments' types (:func:`fuzzyship.engine.compiled_for`), which
        every line's row shares (:attr:`_own_rows`: of one type)."""
        table = self.table
        lo, hi = self.speed_range
        rows = self._own_rows
        args = (table.data, table.index, 0, rows[0], 0.0, 1.0, self.first_step, _RTOL,
                self.atol, float(lo), _NO_FORCE)
        one_step = engine.compiled_for(engine.one_step, args)
        if len({(r.dtype, r.ndim, r.flags.c_contiguous, r.flags.writeable)
                for r in rows}) != 1:  # not so today (_own_rows): dispatch, to be safe
            one_step = engine.one_step
        return (table.data, table.index, rows, self.first_step, self.atol, lo, hi, one_step)

    @functools.cached_property
    def first_step(self) -> float:
        """The engine's first trial step [s], ``STEP_RATE * m / a_max``: a tenth of the
        fastest rule's time constant."""
        return engine.first_trial_step(self.total_mass, self.table.max_slope)

    @functools.cached_property
    def atol(self) -> float:
        """The engine's absolute tolerance [m/s]: ``ATOL`` times the range's largest
        speed (at least 1 m/s)."""
        return engine.ATOL * max(1.0, *(abs(x) for x in self.speed_range))

    def local_models(self, dt: float | None = None) -> tuple[LocalModel, ...]:
        """Affine state-space model of each rule, in the order of :attr:`rules`.

        For PDC/LMI design: ``du/dt = A_i u + B_i T + affine_i`` holds exactly for
        rule ``i``'s nominal line (slope ``a_i``, through R at the rule's node:
        :attr:`Rule.nominal_intercept`), and the TS model is their weighted blend.

        Parameters
        ----------
        dt : float, optional
            Sample time [s] > 0: return the zero-order-hold discretisations
            ``u[k+1] = A_i u[k] + B_i T[k] + affine_i`` instead
            (:meth:`LocalModel.discretize`). Default None, continuous time.
        """
        if dt is not None:
            dt = check_positive("dt", dt)
        m = self.total_mass
        out = []
        for r in self.rules:
            local = LocalModel(
                regime=r.regime,
                interval=r.interval,
                A=np.array([[-r.slope / m]]),
                B=np.array([[1.0 / m]]),
                C=np.array([[1.0]]),
                D=np.array([[0.0]]),
                affine=-r.nominal_intercept / m,
                affine_lower_speed=-r.upper_intercept / m,
                affine_upper_speed=-r.lower_intercept / m,
            )
            out.append(local if dt is None else local.discretize(dt))
        return tuple(out)

    def linearize(self, u0: float, line: str = "nominal", dt: float | None = None) -> LocalModel:
        """Deprecated alias of :meth:`jacobian` (``fs.linearize`` is the secant and
        tangent of a curve; this is the Jacobian of the model).

        .. deprecated::
            Use :meth:`jacobian`; this alias emits a :class:`DeprecationWarning`.

        Parameters
        ----------
        u0 : float
            Operating speed [m/s] inside the speed range.
        line : {'nominal', 'lower_bound', 'upper_bound'}
            The blended line, by the speed bound it gives (:data:`LINES`); the
            deprecated ``'upper'``/``'lower'`` name the resistance lines.
        dt : float, optional
            Sample time [s] > 0, or None for continuous time.
        """
        warnings.warn("SurgeModel.linearize is deprecated; use SurgeModel.jacobian (the same "
                      "arguments and result)", DeprecationWarning, stacklevel=2)
        return self.jacobian(u0, line, dt)

    def jacobian(self, u0: float, line: str = "nominal", dt: float | None = None) -> LocalModel:
        """Jacobian linearization of the blended model at speed ``u0`` [m/s].

        ``d(du)/dt = A du + B dT`` about the equilibrium ``T0 = R_line(u0)``, with
        ``A = -R_line'(u0)/m`` [1/s] from the analytic derivative of the blend.
        The affine term is ``(R_line'(u0) u0 - R_line(u0))/m`` [m/s^2]:
        ``du/dt = A u + B T + affine`` matches the blend to first order at ``u0``.

        Parameters
        ----------
        u0 : float
            Operating speed [m/s] inside the speed range.
        line : {'nominal', 'lower_bound', 'upper_bound'}
            The blended line, by the speed bound it gives (:data:`LINES`); the
            deprecated ``'upper'``/``'lower'`` name the resistance lines.
        dt : float, optional
            Sample time [s] > 0: return the zero-order-hold discretisation
            (:meth:`LocalModel.discretize`). Default None, continuous time.
        """
        li = blend.line_index(line)
        if dt is not None:
            dt = check_positive("dt", dt)
        speed = self.check_speed(u0, "u0")
        if speed.size != 1:
            raise ParameterError(
                f"u0 must be one operating speed [m/s], got an array of shape {speed.shape}; "
                "call jacobian once per speed (local_models() gives every rule's model)")
        u0 = float(speed.reshape(()))
        m = self.total_mass
        r0 = float(blend.evaluate(self.table, u0, li))
        dr = float(blend.evaluate(self.table, u0, li, slope=True)[1])
        # a hull's resistance grows with speed, astern too; a dip far below the largest
        # slope (1e-7 of it at rest on a steep power law) moves no pole that matters
        if dr < -DIP_SLOPE_SHARE * self.table.max_slope:
            warn_at_caller(
                f"the {blend.LINE_NAMES[li]} line of the blend decreases at u0 = {u0!r} "
                f"m/s (dR/du = {dr:.4g} N s/m): a local dip of the blend between rule "
                f"nodes, so this linearization has an unstable pole A = {-dr / m:.3g} 1/s "
                "that the ship does not have (at a rule node the slope is the one above "
                "it); linearize away from the dip, which starts at a node "
                "(model.regime_nodes; docs/ts_model.md, 'Local dips')",
                LinearizationWarning)
        affine = (-r0 + dr * u0) / m
        local = LocalModel(
            regime=self.dominant_regime(u0),
            interval=(u0, u0),
            A=np.array([[-dr / m]]),
            B=np.array([[1.0 / m]]),
            C=np.array([[1.0]]),
            D=np.array([[0.0]]),
            affine=affine,
            affine_lower_speed=affine,
            affine_upper_speed=affine,
        )
        return local if dt is None else local.discretize(dt)

    def regime_nodes(self, name: str) -> tuple[float, ...]:
        """Rule nodes [m/s] of regime ``name`` (its rules' hats peak there)."""
        for r, nodes in zip(self.regimes, self.table.nodes, strict=True):
            if r.name == name:
                return tuple(nodes.tolist())
        raise ParameterError(f"no regime {name!r}; the model has {[r.name for r in self.regimes]}")

    def dominant_regime(self, u: float) -> str:
        """Name of the regime with the largest weight at speed ``u`` [m/s]."""
        w = self.regime_weights(np.array([u]))[:, 0]
        return self.regimes[int(np.argmax(w))].name

    def thrust_for_speed(self, u, line: str = "nominal"):
        """Steady thrust [N] that holds speed ``u`` [m/s]: ``R_line(u)``.

        Parameters
        ----------
        u : float or array_like
            Speeds [m/s], any shape.
        line : {'nominal', 'lower_bound', 'upper_bound'}
            The blended line, by the speed bound it gives (:data:`LINES`); the
            deprecated ``'upper'``/``'lower'`` name the resistance lines.
        """
        li = blend.line_index(line)
        return _as_given(u, blend.evaluate(self.table, self.check_speed(u), li))

    def equilibrium_speed(self, thrust: float, line: str = "nominal") -> float:
        """Steady speed [m/s] at constant ``thrust`` [N]: the root of ``R_line(u) = T``.

        Parameters
        ----------
        thrust : float
            Constant net thrust [N].
        line : {'nominal', 'lower_bound', 'upper_bound'}
            The blended line: ``'lower_bound'`` (the upper resistance line) gives the
            lower bound of the true steady speed, ``'upper_bound'`` the upper bound. The
            deprecated ``'upper'``/``'lower'`` name the resistance lines.
        """
        i = blend.line_index(line)
        line = LINES[i]
        thrust = float(check_finite("thrust", thrust))
        lo, hi = self.speed_range

        def f(u):
            return float(blend.evaluate(self.table, u, i)) - thrust

        f_lo, f_hi = f(lo), f(hi)
        if f_lo > 0 or f_hi < 0:
            raise DomainError(
                f"thrust {thrust!r} N has no steady speed in speed_range {list(self.speed_range)}"
                f" m/s: the {line!r} line's resistance spans [{f_lo + thrust:.7g}, "
                f"{f_hi + thrust:.7g}] N"
            )
        # the nominal is exact at the nodes (R(0) = 0 among them): a node that solves
        # it exactly is the answer, e.g. 0 at zero thrust, where R is flat and the
        # blend's rounding would leave Brent's method in noise
        k = self.table.kinks
        exact = k[blend.evaluate(self.table, k, i) == thrust]
        if exact.size:
            return float(exact[0])
        root, info = optimize.brentq(f, lo, hi, xtol=1e-13, rtol=1e-15, full_output=True,
                                     disp=False)
        return float(root)

    # -- propulsion ---------------------------------------------------------------

    def shaft_speed_thrust(self, shaft_speed):
        """Thrust callable ``f(t, u)`` [N] from a shaft-speed programme [rev/s].

        Needs a propeller.

        Parameters
        ----------
        shaft_speed : float or callable
            Shaft speed n [rev/s]: a constant, a callable ``t -> n`` of time [s], or a
            feedback law ``(t, u) -> n`` of time and speed [m/s].
        """
        if self.propeller is None:
            raise ParameterError(
                f"model {self.name!r} has no propeller; give thrust instead of shaft speed"
            )
        return self.propeller.thrust_function(shaft_speed)

    # -- simulation (see fuzzyship.simulate) -------------------------------------

    def simulate(self, thrust=None, t=None, u0=None, **kwargs):
        """:func:`fuzzyship.simulate.simulate` of this model, whose docstring and
        signature :mod:`fuzzyship.simulate` puts here on import."""
        from .simulate import simulate

        return simulate(self, thrust, t, u0, **kwargs)

    def __repr__(self):
        return (
            f"SurgeModel(name={self.name!r}, mass={self.mass!r}, added_mass={self.added_mass!r}, "
            f"speed_range={self.speed_range!r}, tolerance={self.tolerance!r}, "
            f"regimes={[r.name for r in self.regimes]}, rules={len(self.rules)})"
        )
