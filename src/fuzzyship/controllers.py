"""Speed controllers designed from the Takagi-Sugeno local models.

Controllers live outside the plant (a plant has no side effects); each one here is a
frozen object whose methods are pure functions of their arguments.

* :class:`SpeedFeedback`: the static law ``T = R_nom(u_ref) + K (u_ref - u)``,
  saturated. It is a thrust callable ``f(t, u)``, so
  :func:`fuzzyship.simulate.simulate` gives *guaranteed* speed bounds of the
  closed loop (comparison principle; each bound sees the thrust at its own speed).
* :class:`ScheduledPI`: ``T = R_nom(u_ref) + k_p(u) e + k_i(u) z`` with ``e = u_ref - u``
  and the integrator state ``z' = e`` (plus back-calculation anti-windup). Gains are
  blended with the normalised rule weights ``h_i(u)``. Its state makes it more than a
  ``f(t, u)``: simulate it as an augmented system (e.g. with
  :func:`fuzzyship.control.controller_nlsys` and python-control).
* :func:`pi_gains` places the poles of one local model under PI control;
  :meth:`ScheduledPI.from_poles` does so rule by rule.
* :func:`pdc_gains` designs the same controller structure by parallel distributed
  compensation (PDC): LMIs with a common Lyapunov matrix, solved with cvxpy
  (optional extra ``lmi``).

Glossary
--------
=========  ===============================================  =========
e          speed error ``u_ref - u``                        [m/s]
z          integral of the speed error                      [m]
k_p        proportional gain                                [N s/m]
k_i        integral gain                                    [N/m]
h_i(u)     normalised weight of rule i (sum to 1)           [-]
a_i        slope of rule i's lines                          [N s/m]
m          total mass ``mass + added_mass``                 [kg]
=========  ===============================================  =========

References
----------
.. [1] Tanaka, K. & Wang, H.O. (2001). *Fuzzy Control Systems Design and Analysis: A
   Linear Matrix Inequality Approach*. Wiley. (PDC stability conditions: Ch. 2;
   decay rate and input constraint: Ch. 3.)
.. [2] Astrom, K.J. & Hagglund, T. (2006). *Advanced PID Control*. ISA.
   (Integrator windup and back-calculation.)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .errors import ParameterError, check_finite, check_positive, check_real, install_hint
from .propulsion import engine_computes_its_thrust

__all__ = [
    "pi_gains",
    "ScheduledPI",
    "SpeedFeedback",
    "PropellerLimits",
    "PDCDesign",
    "pdc_gains",
]


def pi_gains(local_model, natural_frequency: float, damping: float = 1.0) -> tuple[float, float]:
    """PI gains that place the poles of one first-order local model.

    Parameters
    ----------
    local_model : LocalModel or control.StateSpace
        ``du/dt = A u + B T`` with 1x1 ``A`` [1/s] and ``B`` [1/kg], continuous (a
        sampled model, ``dt`` set, is refused).
    natural_frequency : float
        Closed-loop natural frequency ``w`` [rad/s], > 0.
    damping : float
        Closed-loop damping ratio ``zeta`` [-], > 0.

    Returns
    -------
    (k_p, k_i) : tuple of float
        [N s/m] and [N/m] for ``T = k_p e + k_i z``, ``z' = e``, ``e = u_ref - u``.

    Notes
    -----
    The loop's characteristic polynomial is ``s^2 + (B k_p - A) s + B k_i``; matching it
    with ``s^2 + 2 zeta w s + w^2`` gives ``k_p = (2 zeta w + A)/B`` and
    ``k_i = w^2/B``. With ``A = -a/m`` and ``B = 1/m``: ``k_p = 2 zeta w m - a``.
    """
    w = check_positive("natural_frequency", natural_frequency)
    zeta = check_positive("damping", damping)
    if isinstance(local_model, tuple):  # control.to_statesp's (system, operating point)
        raise ParameterError(
            "local_model is a tuple; fuzzyship.control.to_statesp returns (system, "
            "operating point): give the system, to_statesp(model, u)[0]")
    dt = getattr(local_model, "dt", None)
    if dt not in (None, 0) and dt is not False:
        # the formula is the continuous loop's; a sampled A = exp(A_c dt) gave a k_p 11.7
        # times too large, without a word
        period = "unspecified" if dt is True else f"{dt!r} s"
        raise ParameterError(
            f"local_model is sampled (dt = {period}); pi_gains places the poles of the "
            "continuous loop: give the continuous model (model.jacobian(u) or "
            "model.local_models() without dt, or control's state space before c2d)")
    A = np.asarray(local_model.A, dtype=float)
    B = np.asarray(local_model.B, dtype=float)
    if A.shape != (1, 1) or B.shape[0] != 1 or B.shape[1] < 1 or B[0, 0] == 0.0:
        raise ParameterError(
            f"local_model must be first order with a non-zero thrust input: expected A of "
            f"shape (1, 1) and B[0, 0] != 0, got A {A.shape}, B {B.tolist()!r}"
        )
    a, b = float(A[0, 0]), float(B[0, 0])
    return (2.0 * zeta * w + a) / b, w * w / b


@dataclass(frozen=True)
class PropellerLimits:
    """Thrust limits ``(lowest, highest)`` [N] of a propeller at full astern/ahead.

    Calling it with speeds ``u`` [m/s] returns the net thrust at ``-max_shaft_speed``
    and ``+max_shaft_speed``; use it as ``thrust_limits`` of a controller. A
    :class:`SpeedFeedback` with these limits runs inside the compiled engine when the
    propeller is a plain :class:`~fuzzyship.propulsion.Propeller`
    (:func:`~fuzzyship.propulsion.engine_computes_its_thrust`), with an estimated margin,
    and is refused where the limits cross at speeds the law sees (:meth:`check_apart`);
    any other propeller runs its own Python ``net_thrust``.
    """

    propeller: object

    def __post_init__(self):
        if getattr(self.propeller, "max_shaft_speed", None) is None:
            raise ParameterError(
                f"propeller must be a fuzzyship.Propeller with a max_shaft_speed, "
                f"got {self.propeller!r}"
            )

    def __call__(self, u):
        """``(lowest, highest)`` net thrust [N] the propeller can give at speeds ``u`` [m/s]."""
        n = self.propeller.max_shaft_speed
        return self.propeller.net_thrust(u, -n), self.propeller.net_thrust(u, n)

    def check_apart(self, lo: float, hi: float) -> None:
        """Refuse a propeller whose full astern thrust exceeds its full ahead one at a
        speed in ``[lo, hi]`` [m/s], the speeds a law sees (the law itself refuses such
        limits where it meets them). Their difference over 2 is ``(1 - t) rho D^4 n^2
        (k_0 + k_2 J^2 + ...)``, the even terms of ``K_T``: for a plain
        :class:`~fuzzyship.propulsion.Propeller` it is checked at the ends and at every
        turning point of that polynomial inside (exactly), and for any propeller on a
        fine grid of 2001 speeds.
        """
        speeds = np.linspace(lo, hi, 2001)
        prop = self.propeller
        if engine_computes_its_thrust(prop):
            # exactly: the even part P(J) = sum of k_j J^j, j even, is the sign of
            # ahead - astern; its least value on [J(lo), J(hi)] is at an end or at a root
            # of P' inside (a narrow dip between grid points is not missed)
            even = np.array([k if j % 2 == 0 else 0.0 for j, k in enumerate(prop.kt)])
            scale = (1.0 - prop.wake_fraction) / (prop.diameter * prop.max_shaft_speed)
            j_lo, j_hi = sorted((lo * scale, hi * scale))
            turns = np.polynomial.polynomial.polyroots(
                np.polynomial.polynomial.polyder(even)) if even.size > 2 else []
            inside = [float(r.real) for r in np.atleast_1d(turns)
                      if abs(r.imag) < 1e-12 and j_lo < r.real < j_hi]
            candidates = np.array([j_lo, j_hi, *inside]) / scale
            speeds = np.union1d(speeds, candidates)
        low, high = self(speeds)
        crossed = np.flatnonzero(~(np.asarray(low) <= np.asarray(high)))
        if crossed.size:
            i = int(crossed[0])
            raise ParameterError(
                f"PropellerLimits: at u = {float(speeds[i]):.6g} m/s the propeller's full "
                f"astern thrust {float(low[i]):.9g} N exceeds its full ahead thrust "
                f"{float(high[i]):.9g} N (its K_T's even terms are negative there), so they "
                f"are no limits within the speeds [{lo:.6g}, {hi:.6g}] m/s the law sees")


def _check_limits(limits):
    """None, a pair of numbers ``(low, high)`` [N], or a callable ``u -> (low, high)``."""
    if limits is None or callable(limits):
        return limits
    try:
        lo, hi = (float(v) for v in check_real("thrust_limits", limits))
    except (TypeError, ValueError):
        raise ParameterError(
            f"thrust_limits must be None, a pair (low, high) [N] or a callable u -> (low, "
            f"high), got {limits!r}"
        ) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ParameterError(f"thrust_limits must be finite with low < high, got {limits!r}")
    return (lo, hi)


def _saturate(limits, u, demand):
    if limits is None:
        return demand
    if not callable(limits):
        return np.clip(demand, *limits)
    lo, hi = limits(u)
    # np.clip of low > high quietly gives high: a callable's limits are checked here
    if type(lo) is float and type(hi) is float:  # one speed: no numpy on the way
        if lo <= hi:
            return min(max(demand, lo), hi) if type(demand) is float else np.clip(demand, lo, hi)
        lo, hi = np.array(lo), np.array(hi)
    elif np.all(np.asarray(lo) <= np.asarray(hi)):
        return np.clip(demand, lo, hi)
    speeds, low, high = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (u, lo, hi)))
    bad = np.flatnonzero(~(low <= high))
    if bad.size:
        at, below, above = (float(v.flat[bad[0]]) for v in (speeds, low, high))
        raise ParameterError(
            f"thrust_limits({at!r} m/s) gave low = {below!r} N above high = {above!r} N (or "
            "a NaN); a callable must return (low, high) with low <= high")
    return np.clip(demand, lo, hi)


def _feedforward(model, u_ref):
    """``R_nom(u_ref)`` [N]; refuses a reference outside the speed range."""
    if np.ndim(u_ref) == 0:
        return float(model.thrust_for_speed(float(u_ref)))
    return model.thrust_for_speed(u_ref)


def _reference_at(reference, t):
    return reference(t) if callable(reference) else reference


def _clip_speed(model, u):
    lo, hi = model.speed_range
    return np.clip(np.asarray(u, dtype=float), lo, hi)


def _per_rule(model, name, values):
    arr = check_finite(name, values)
    if arr.shape != (len(model.rules),):
        raise ParameterError(
            f"{name} must hold one gain per rule: expected {len(model.rules)} values, "
            f"received {arr.size}"
        )
    arr = arr.copy()
    arr.flags.writeable = False
    return arr


def _schedule(model) -> tuple:
    """Per regime: its membership, its rules' peak speeds and their indices."""
    out = []
    for regime in model.regimes:
        index = np.array([i for i, r in enumerate(model.rules) if r.regime == regime.name])
        rules = [model.rules[i] for i in index]
        peaks = np.array([r.interval[0] if r.hat is None else r.hat[1] for r in rules])
        out.append((regime.membership, peaks, index))
    return tuple(out)


@dataclass(frozen=True, eq=False)
class SpeedFeedback:
    """Static speed feedback ``T = R_nom(u_ref(t)) + gain (u_ref(t) - u)``, saturated.

    Parameters
    ----------
    model : SurgeModel
        Gives the feedforward ``R_nom(u_ref)`` [N].
    reference : float, Programme or callable
        Speed reference ``u_ref`` [m/s]: a constant, a
        :class:`~fuzzyship.programme.Programme` of corners, or a function of time [s];
        it must stay in ``model.speed_range``. With a constant or a Programme and
        constant ``thrust_limits`` the law runs inside the compiled simulation loop.
    gain : float
        Proportional gain ``K`` [N s/m], >= 0.
    thrust_limits : None, (float, float) or callable
        Saturation ``(low, high)`` [N], constant or a function of speed (e.g.
        :class:`PropellerLimits`).

    Notes
    -----
    The thrust does not grow with speed (``dT/du = -K <= 0``, and saturation keeps
    that), so both the simulated bounds and the a-priori band :meth:`SurgeModel.band`
    hold in closed loop. The steady speed of the TS model is ``u_ref`` exactly; that
    of the real ship differs by at most about ``g/(2(K + a))`` with ``g`` the force
    gap.
    """

    model: object
    reference: float | Callable
    gain: float
    thrust_limits: object = None

    def __post_init__(self):
        object.__setattr__(self, "gain", check_positive("gain", self.gain, allow_zero=True))
        if not callable(self.reference):
            object.__setattr__(
                self, "reference", float(self.model.check_speed(self.reference, "reference"))
            )
        object.__setattr__(self, "thrust_limits", _check_limits(self.thrust_limits))

    @classmethod
    def from_time_constant(cls, model, reference: float, time_constant: float, **kwargs):
        """Gain that gives the closed loop linearized at ``reference`` a time constant.

        ``m/tau = R_nom'(u_ref) + K``, so ``K = m/tau - R_nom'(u_ref)`` [N s/m]; refused
        if ``tau`` [s] is slower than the open loop there (``K < 0``).
        """
        tau = check_positive("time_constant", time_constant)
        slope = float(model.resistance_derivative(reference))
        gain = model.total_mass / tau - slope
        if gain < 0:
            raise ParameterError(
                f"time_constant = {tau!r} s is slower than the open-loop time constant "
                f"{model.total_mass / slope!r} s at u = {reference!r} m/s; choose a smaller one"
            )
        return cls(model, reference, gain, **kwargs)

    def __call__(self, t, u):
        """Net thrust [N] at time ``t`` [s] and speed(s) ``u`` [m/s]."""
        r = _reference_at(self.reference, t)
        demand = _feedforward(self.model, r) + self.gain * (r - np.asarray(u, dtype=float))
        return _saturate(self.thrust_limits, u, demand)


@dataclass(frozen=True, eq=False)
class ScheduledPI:
    """Gain-scheduled PI speed controller with feedforward and anti-windup.

    ``T = sat(R_nom(u_ref) + k_p(u) e + k_i(u) z)``, ``e = u_ref - u``, and

        ``z' = e + (T - T_demand) / (k_i(u) tracking_time)``

    (back-calculation, [2]; without ``tracking_time`` the integrator runs freely).
    ``k_p(u) = sum_i h_i(u) k_p,i`` and the same for ``k_i``, with the normalised rule
    weights ``h_i`` of ``model`` at ``u`` clipped to the speed range.

    Parameters
    ----------
    model : SurgeModel
        Its rules give the scheduling weights and ``R_nom`` the feedforward.
    proportional, integral : sequence of float
        ``k_p,i`` [N s/m] and ``k_i,i`` [N/m], one per rule (``model.rules`` order).
    thrust_limits : None, (float, float) or callable
        Saturation ``(low, high)`` [N], constant or a function of speed.
    tracking_time : float, optional
        Anti-windup time constant [s]; needs ``k_i(u) > 0``.
    feedforward : bool
        Add ``R_nom(u_ref)`` (default True).
    """

    model: object
    proportional: np.ndarray
    integral: np.ndarray
    thrust_limits: object = None
    tracking_time: float | None = None
    feedforward: bool = True
    _schedule: tuple = field(init=False, repr=False)

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "proportional", _per_rule(self.model, "proportional", self.proportional))
        set_(self, "integral", _per_rule(self.model, "integral", self.integral))
        set_(self, "thrust_limits", _check_limits(self.thrust_limits))
        set_(self, "_schedule", _schedule(self.model))
        if self.tracking_time is not None:
            set_(self, "tracking_time", check_positive("tracking_time", self.tracking_time))
            if np.any(self.integral <= 0):
                raise ParameterError(
                    "tracking_time (anti-windup) needs every integral gain > 0, got "
                    f"min {float(self.integral.min())!r} N/m"
                )

    @classmethod
    def from_poles(
        cls,
        model,
        natural_frequency: float | Sequence[float],
        damping: float = 1.0,
        **kwargs,
    ) -> ScheduledPI:
        """Place the poles of every rule's local model (:func:`pi_gains`).

        ``natural_frequency`` [rad/s] is one value, or one per rule.
        """
        n = len(model.rules)
        w = np.broadcast_to(check_finite("natural_frequency", natural_frequency), (n,))
        gains = np.array(
            [pi_gains(lm, float(wi), damping)
             for lm, wi in zip(model.local_models(), w, strict=True)]
        )  # (n_rules, 2)
        kp, ki = gains[:, 0], gains[:, 1]
        return cls(model, kp, ki, **kwargs)

    def gains(self, u):
        """Scheduled ``(k_p(u), k_i(u))`` [N s/m, N/m] at speeds ``u`` [m/s].

        Equal to ``sum_i h_i(u) k_i`` with ``h = model.rule_weights(u)`` (clipped to the
        range), evaluated as the model does: within a regime the rule weights are the
        hat functions on its nodes, so their blend is linear interpolation.
        """
        if np.ndim(u) == 0:
            return self._scalar_gains(float(u))
        u = _clip_speed(self.model, u)
        num_p = np.zeros_like(u)
        num_i = np.zeros_like(u)
        den = np.zeros_like(u)
        for membership, peaks, index in self._schedule:
            mu = membership(u)
            num_p += mu * np.interp(u, peaks, self.proportional[index])
            num_i += mu * np.interp(u, peaks, self.integral[index])
            den += mu
        return num_p / den, num_i / den

    def _scalar_gains(self, u: float) -> tuple[float, float]:
        """:meth:`gains` at one speed, in plain Python for the inner loop of a solver."""
        lo, hi = self.model.speed_range
        u = lo if u < lo else hi if u > hi else u
        num_p = num_i = den = 0.0
        for membership, peaks, index in self._schedule:
            mu = membership.scalar(u)
            if mu == 0.0:
                continue
            num_p += mu * float(np.interp(u, peaks, self.proportional[index]))
            num_i += mu * float(np.interp(u, peaks, self.integral[index]))
            den += mu
        return num_p / den, num_i / den

    def demand(self, u_ref, u, z):
        """Unsaturated thrust demand [N]."""
        kp, ki = self.gains(u)
        e = u_ref - np.asarray(u, dtype=float)
        ff = _feedforward(self.model, u_ref) if self.feedforward else 0.0
        return ff + kp * e + ki * z

    def thrust(self, u_ref, u, z):
        """Saturated thrust [N] for reference ``u_ref`` and speed ``u`` [m/s], state ``z`` [m]."""
        return _saturate(self.thrust_limits, u, self.demand(u_ref, u, z))

    def integrator_rate(self, u_ref, u, z):
        """``dz/dt`` [m/s]: the speed error plus the anti-windup correction."""
        e = u_ref - np.asarray(u, dtype=float)
        if self.tracking_time is None:
            return e
        demand = self.demand(u_ref, u, z)
        thrust = _saturate(self.thrust_limits, u, demand)
        _, ki = self.gains(u)
        return e + (thrust - demand) / (ki * self.tracking_time)


@dataclass(frozen=True, eq=False)
class PDCDesign:
    """Result of :func:`pdc_gains`.

    Attributes
    ----------
    controller : ScheduledPI
        ``T = R_nom(u_ref) - sum_j h_j(u) F_j x`` written as a scheduled PI
        (``k_p,j = F_j[0]``, ``k_i,j = F_j[1]``, since ``x = [u - u_ref, z_neg]``).
    gains : ndarray
        ``F_j`` of shape (n_rules, 2) [N s/m, N/m].
    lyapunov : ndarray
        Common ``P = X^-1`` of ``V(x) = x' P x`` in SI units (2, 2).
    decay_rate : float
        Guaranteed decay rate of ``V`` is at least ``2 decay_rate`` [1/s] for the TS
        closed loop.
    input_bound : float
        ``|T - R_nom(u_ref)| <= input_bound`` [N] along TS trajectories from ``x0``.
    status : str
        The solver's status.
    certified_decay_rate : float
        The decay rate [1/s] that the returned ``lyapunov`` and ``gains`` certify,
        checked after the solve by generalised eigenvalues (at least ``decay_rate``:
        the LMIs are solved for a rate 0.1 % higher, so the solver's tolerance does not
        eat into it).
    """

    controller: ScheduledPI
    gains: np.ndarray
    lyapunov: np.ndarray
    decay_rate: float
    input_bound: float
    status: str
    certified_decay_rate: float = math.nan


def _overlapping_pairs(model):
    """Rule pairs ``i < j`` whose weights can both be non-zero at one speed."""
    rules = model.rules
    pairs = []
    for i in range(len(rules)):
        for j in range(i + 1, len(rules)):
            a = max(rules[i].interval[0], rules[j].interval[0])
            b = min(rules[i].interval[1], rules[j].interval[1])
            if a < b:
                pairs.append((i, j))
    return pairs


def pdc_gains(
    model,
    *,
    decay_rate: float,
    initial_error: float,
    time_unit: float = 100.0,
    force_unit: float = 1e6,
    solver: str | None = None,
) -> PDCDesign:
    """PDC speed controller with integral action, by LMIs with a common Lyapunov matrix.

    Parameters
    ----------
    model : SurgeModel
        Its local models ``A_i = -a_i/m``, ``B = 1/m`` and rule weights.
    decay_rate : float
        ``alpha`` [1/s] > 0: ``dV/dt <= -2 alpha V`` for the TS closed loop.
    initial_error : float
        Largest ``|u(0) - u_ref|`` [m/s] (with ``z(0) = 0``) for which the input bound
        is to hold; the bound is minimised.
    time_unit, force_unit : float
        Scaling of time [s] and force [N] inside the LMIs, for conditioning.
    solver : str, optional
        cvxpy solver name; by default Clarabel when installed (an interior-point SDP
        solver, much faster here than SCS), else cvxpy's choice.

    Returns
    -------
    PDCDesign

    Raises
    ------
    ImportError
        Without cvxpy (``pip install "fuzzyship[lmi]"``).
    ParameterError
        If the LMIs are infeasible for this decay rate.

    Notes
    -----
    State ``x = [u - u_ref, zeta]`` with ``zeta' = u - u_ref`` (``zeta = -z``), so rule
    ``i`` reads ``x' = A_i x + B v`` with ``A_i = [[-a_i/m, 0], [1, 0]]``,
    ``B = [[1/m], [0]]`` and ``v = T - R_nom(u_ref)``. With ``X > 0``, ``M_i = F_i X``
    (the relaxed PDC conditions of [1], Ch. 2, with the decay-rate and
    input-constraint LMIs of its Ch. 3):

    * ``A_i X + X A_i' - B M_i - M_i' B' + 2 alpha X < 0`` for every rule;
    * ``(A_i + A_j) X + X (A_i + A_j)' - B (M_i + M_j) - (M_i + M_j)' B'
      + 4 alpha X <= 0`` for overlapping rules ``i < j``;
    * ``[[1, x0'], [x0, X]] >= 0`` and ``[[X, M_i'], [M_i, mu^2]] >= 0``, giving
      ``|v| <= mu`` from ``x0 = [initial_error, 0]``.

    Only the input bound is minimised, so the gains of rules that do not set it are one
    feasible choice among many (another solver may return others, equally certified).

    The certificate is for the TS blend of the local models. About a reference the
    TS error dynamics also carry the term ``sum_i h_i(u) (A_i u_ref + affine_i) +
    R_nom(u_ref)/m``, which vanishes at ``u = u_ref`` and which the integrator
    absorbs; check the closed loop on the non-linear ship by simulation (or with the
    guaranteed bounds of a static law).
    """
    try:
        import cvxpy as cp
    except ImportError as exc:
        raise ImportError(
            "pdc_gains needs cvxpy, which is not installed; install it with: "
            f"{install_hint('lmi')}"
        ) from exc
    alpha = check_positive("decay_rate", decay_rate)
    e0 = float(check_finite("initial_error", initial_error))
    tu = check_positive("time_unit", time_unit)
    fu = check_positive("force_unit", force_unit)
    m = model.total_mass
    # scaled units: time in time_unit, force in force_unit, speeds and z in m/s, m/s*tu
    As = [np.array([[-r.slope / m * tu, 0.0], [1.0, 0.0]]) for r in model.rules]
    Bs = np.array([[fu * tu / m], [0.0]])  # (2, 1) input matrix
    # a little faster than asked, so that the solver's tolerance leaves what was asked
    a_s = alpha * tu * (1.0 + _PDC_RATE_MARGIN)
    n = len(As)
    X = cp.Variable((2, 2), symmetric=True)
    M = [cp.Variable((1, 2)) for _ in range(n)]
    mu2 = cp.Variable(nonneg=True)
    eps = 1e-6
    eye = np.eye(2)

    def lyap(A, Mi):  # A X + X A' - B M - M' B'
        return A @ X + X @ A.T - Bs @ Mi - Mi.T @ Bs.T

    cons = [X >> eps * eye]
    x0 = np.array([[e0], [0.0]])
    cons.append(cp.bmat([[np.ones((1, 1)), x0.T], [x0, X]]) >> 0)
    for i in range(n):
        cons.append(lyap(As[i], M[i]) + 2 * a_s * X << -eps * eye)
        cons.append(cp.bmat([[X, M[i].T], [M[i], mu2 * np.ones((1, 1))]]) >> 0)
    for i, j in _overlapping_pairs(model):
        cons.append(lyap(As[i], M[j]) + lyap(As[j], M[i]) + 4 * a_s * X << 0)
    problem = cp.Problem(cp.Minimize(mu2), cons)
    if solver is None and "CLARABEL" in cp.installed_solvers():
        solver = "CLARABEL"
    problem.solve(solver=solver)
    if problem.status not in ("optimal", "optimal_inaccurate"):
        raise ParameterError(
            f"PDC LMIs are {problem.status} for decay_rate = {alpha!r} 1/s and "
            f"initial_error = {e0!r} m/s; lower the decay rate"
        )
    Xv = np.array(X.value)
    Xi = np.linalg.inv(Xv)
    F_s = np.vstack([np.asarray(Mi.value) @ Xi for Mi in M])  # (n, 2) scaled gains
    # back to SI: v [N] = F x with x = [m/s, m]
    F = F_s * np.array([fu, fu / tu])
    P = Xi * np.array([[1.0, 1.0 / tu], [1.0 / tu, 1.0 / tu**2]])
    certified = (_certified_decay_rate(model, P, F)
                 if np.all(np.linalg.eigvalsh(P) > 0.0) else -math.inf)  # V must be > 0
    if not certified >= alpha:
        raise ParameterError(
            f"the PDC LMIs solved to {problem.status!r} for decay_rate = {alpha!r} 1/s, but "
            f"the returned Lyapunov matrix and gains certify only {certified!r} 1/s (the "
            "solver's accuracy); lower the decay rate or choose another solver"
        )
    # v = -F x = F0 (u_ref - u) + F1 z with z = -zeta: a scheduled PI
    controller = ScheduledPI(model, F[:, 0], F[:, 1])
    F.flags.writeable = False
    return PDCDesign(
        controller=controller,
        gains=F,
        lyapunov=P,
        decay_rate=alpha,
        input_bound=math.sqrt(float(mu2.value)) * fu,
        status=problem.status,
        certified_decay_rate=certified,
    )


#: How much faster [-, relative] than asked the PDC LMIs ask for decay.
_PDC_RATE_MARGIN = 1e-3


def _certified_decay_rate(model, P, F) -> float:
    """The largest ``alpha`` [1/s] with ``G' P + P G + k alpha P <= 0`` for every rule's
    closed loop ``G = A_i - B F_i`` (k = 2) and every overlapping pair's ``A_i - B F_j
    + A_j - B F_i`` (k = 4): the conditions of :func:`pdc_gains` in ``P = X^-1``, by
    generalised eigenvalues of ``(G' P + P G, P)``."""
    from scipy.linalg import eigh

    m = model.total_mass
    B = np.array([[1.0 / m], [0.0]])
    A = [np.array([[-r.slope / m, 0.0], [1.0, 0.0]]) for r in model.rules]
    loops = [(A[i] - B @ F[i:i + 1], 2.0) for i in range(len(A))]
    loops += [(A[i] - B @ F[j:j + 1] + A[j] - B @ F[i:i + 1], 4.0)
              for i, j in _overlapping_pairs(model)]
    rate = math.inf
    for G, k in loops:
        top = float(np.max(eigh(G.T @ P + P @ G, P, eigvals_only=True)))
        rate = min(rate, -top / k)
    return rate
