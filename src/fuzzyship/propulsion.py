r"""Propeller thrust from shaft speed: the actuator block of ``m du/dt = T_net - R(u)``.

A fixed-pitch propeller of diameter ``D`` turning at ``n`` revolutions per second in
water of density ``rho`` gives the open-water thrust

.. math::  T = \rho D^4 K_T(J)\, n|n|, \qquad J = \frac{(1 - w) u}{n D},

and the hull feels the net surge force ``(1 - t) T``. ``K_T(J)`` is an open-water
polynomial, ``w`` the wake fraction and ``t`` the thrust deduction. The form, the sign
convention ``n|n|`` and the container-ship numbers are those of Fossen's MSS toolbox,
``container.m``, after Son & Nomoto (1981).

Glossary
--------
=====  ============================================  =========
u      surge speed through the water                 [m/s]
n      shaft speed, **revolutions per second**       [1/s]
D      propeller diameter                            [m]
J      advance ratio ``(1 - w) u / (n D)``           [-]
K_T    open-water thrust coefficient, ``sum k_j J^j``  [-]
w      wake fraction, ``u_P = (1 - w) u``            [-]
t      thrust deduction, ``T_net = (1 - t) T``       [-]
rho    water density                                 [kg/m^3]
=====  ============================================  =========

Shaft speeds are in rev/s throughout; :func:`rpm_to_rev_per_s` and
:func:`rev_per_s_to_rpm` convert.

Zero shaft speed
----------------
``J`` is singular at ``n = 0``, but the thrust need not be. Put ``a = (1 - w) u / D``
[1/s], so that ``J = a / n``. Each term of the polynomial then gives

.. math::  k_j J^j n|n| = k_j a^j\, \mathrm{sgn}(n)^{j-1} |n|^{2-j},

which for ``n != 0`` is exactly the open-water thrust (and therefore exactly MSS):

* ``j = 0``: ``k0 n|n|`` (bollard term);
* ``j = 1``: ``k1 a |n|``, which tends to 0 as ``n`` does;
* ``j = 2``: ``k2 a^2 sgn(n)``, which is bounded but jumps at ``n = 0`` when ``u != 0``;
* ``j >= 3``: ``k_j a^j sgn(n)^{j-1} / |n|^{j-2}``, which is unbounded as ``n -> 0``.

At ``n = 0`` exactly the thrust is defined to be 0 for every polynomial: a stopped
shaft gives no open-water thrust. The drag of a locked or windmilling propeller is not
modelled. A *linear* ``K_T``, which the container ship has, therefore gives a thrust
that is finite and continuous in ``(u, n)`` everywhere. It is smooth except for the
kink of ``|n|`` at ``n = 0`` when ``u != 0``. A polynomial of degree 2 or more is
being used far outside its fitted range as ``|J| -> inf``, so near ``n = 0`` it makes
the thrust jump (degree 2) or blow up (degree >= 3). Use a linear ``K_T``, or keep
``|J|`` inside the fitted range, when the shaft speed passes through zero.

Astern and the four quadrants
-----------------------------
MSS ``container.m`` computes ``J = u_P U / (n D)`` and ``T = rho D^4 K_T(J) n|n|`` with
the *same* ahead polynomial for every sign of ``n``, so ``J < 0`` when the shaft turns
astern. This module does the same. One thing differs: MSS uses the total speed
``U = sqrt(u^2 + v^2) >= 0`` as the inflow, so it cannot tell sternway from headway.
Here the *signed* surge speed ``u`` is used, so the inflow reverses with the ship. The
consequences:

* ``T(-u, -n) = -T(u, n)`` for any polynomial (``J`` is unchanged and ``n|n|`` changes
  sign). The propeller is treated as equally effective astern, which is optimistic:
  real fixed-pitch propellers give less thrust astern, and four-quadrant open-water
  data would be needed to model that.
* Crash stop (``u > 0``, ``n < 0``): with ``k1 < 0``, ``K_T = k0 + |k1||J|`` grows
  with speed, so the braking force exceeds the astern bollard pull. This is right in
  direction, but the magnitude is not calibrated.
* ``u > 0`` with small ``n > 0`` (``J > k0/|k1|`` for a linear ``K_T``): ``K_T < 0``,
  so the propeller brakes like a turbine, as in MSS.

References
----------
.. [1] Son, K.H. & Nomoto, K. (1981). "On the coupled motion of steering and rolling
   of a high speed container ship". J. Soc. Naval Arch. of Japan, Vol. 150; English
   version in Naval Architecture and Ocean Engineering, 20 (1982), 73-83 (as cited
   in MSS ``container.m``).
.. [2] Fossen, T.I. MSS (Marine Systems Simulator) toolbox, ``container.m``
   (container ship, L = 175 m, after [1]); https://github.com/cybergalactic/MSS.
"""

from __future__ import annotations

import inspect
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numba
import numpy as np
from scipy import optimize

from .errors import (
    DomainError,
    LawValueError,
    ParameterError,
    UnitsWarning,
    check_finite,
    check_positive,
    check_real,
)

__all__ = [
    "RPM_DEPRECATED",
    "RPM_INPUT_DEPRECATED",
    "SHAFT_SPEED_SLACK",
    "shaft_speed_limit",
    "Propeller",
    "engine_computes_its_thrust",
    "require_plain_propeller",
    "PropellerThrust",
    "takes_speed",
    "RPM_SLIP",
    "container_ship_propeller",
    "net_thrust_kernel",
    "open_water_kernel",
    "rev_per_s_to_rpm",
    "rpm_to_rev_per_s",
    "within_max_shaft_speed",
]

#: Relative overshoot [-] of ``max_shaft_speed`` that is accepted, and simulated as
#: given: an optimiser's command at its bound (IPOPT, as do-mpc runs it, relaxes bounds
#: by 1e-8 of their size, and returned 160.0000016 rpm against 160 rpm). It is not
#: clipped to the limit: the bounds then hold for the command given (clipping it missed
#: that ship by 1e-6 m/s), and the propeller's K_T does not end at the limit.
SHAFT_SPEED_SLACK = 1e-7


def shaft_speed_limit(nmax) -> float:
    """The largest ``|n|`` [rev/s] taken for ``max_shaft_speed = nmax`` [rev/s]: ``nmax``
    with :data:`SHAFT_SPEED_SLACK`, or ``inf`` for None."""
    return math.inf if nmax is None else float(nmax) * (1.0 + SHAFT_SPEED_SLACK)


#: A callable shaft speed this many times ``max_shaft_speed`` or more [-] is held at the
#: limit (as MSS ``container.m`` saturates a command) with a
#: :class:`~fuzzyship.errors.UnitsWarning`: rpm given for rev/s, likely. A constant or a
#: programme is refused beyond the limit; this is also the hint's threshold there.
RPM_SLIP = 10.0


def within_max_shaft_speed(n, nmax, what: str = "shaft speed n =",
                           error=DomainError) -> None:
    """Check shaft speeds ``n`` [rev/s] against ``±nmax`` [rev/s], with
    :data:`SHAFT_SPEED_SLACK` (nothing is changed: a value within it stands as given).

    Raises ``error`` naming the largest beyond that, after ``what``; the hint that
    ``n`` is in rev/s is given where it is 10 times the limit or more, a slip of units.
    """
    if nmax is None:
        return
    size = np.abs(n)
    if np.any(size > shaft_speed_limit(nmax)):
        bad = float(np.ravel(n)[np.argmax(np.ravel(size))])
        hint = ("n is in rev/s, not rpm" if abs(bad) >= RPM_SLIP * nmax
                else "saturate the command first")
        raise error(
            f"{what} {bad!r} rev/s ({rev_per_s_to_rpm(bad)!r} rpm) exceeds "
            f"max_shaft_speed = {nmax!r} rev/s ({rev_per_s_to_rpm(nmax)!r} rpm); {hint}")


#: Seconds per minute: the one place the rpm <-> rev/s factor lives.
_SECONDS_PER_MINUTE = 60.0

#: What the deprecated ``rpm=`` keyword of the Python API says to write instead.
RPM_DEPRECATED = ("rpm= [rev/min] is deprecated: pass shaft_speed=rpm/60 [rev/s] "
                  "(fuzzyship.propulsion.rpm_to_rev_per_s)")

#: The same for the input name ``'rpm'`` of :mod:`fuzzyship.control` and :mod:`fuzzyship.mpc`.
RPM_INPUT_DEPRECATED = ("input='rpm' [rev/min] is deprecated: pass input='shaft_speed' and "
                        "give the shaft speed in rev/s, rpm/60 "
                        "(fuzzyship.propulsion.rpm_to_rev_per_s)")


def rpm_to_rev_per_s(rpm):
    """Convert a shaft speed from revolutions per minute to revolutions per second.

    Parameters
    ----------
    rpm : float or array_like
        Shaft speed [rpm]; any sign (negative is astern).

    Returns
    -------
    float or numpy.ndarray
        ``rpm / 60`` [1/s]. A float for scalar input.
    """
    n = check_finite("rpm", rpm) / _SECONDS_PER_MINUTE
    return float(n) if n.ndim == 0 else n


def rev_per_s_to_rpm(n):
    """Convert a shaft speed from revolutions per second to revolutions per minute.

    Parameters
    ----------
    n : float or array_like
        Shaft speed [1/s] (rev/s); any sign.

    Returns
    -------
    float or numpy.ndarray
        ``60 n`` [rpm]. A float for scalar input.
    """
    rpm = check_finite("n", n) * _SECONDS_PER_MINUTE
    return float(rpm) if rpm.ndim == 0 else rpm


def _check_fraction(name: str, value, symbol: str) -> float:
    """Return ``value`` as a float in ``[0, 1)``, or raise :class:`ParameterError`."""
    v = check_positive(name, value, allow_zero=True)
    if v >= 1.0:
        raise ParameterError(f"{name} ({symbol}) must be in [0, 1), got {value!r}")
    return v


def _check_kt(kt) -> tuple[float, ...]:
    if isinstance(kt, (str, bytes)) or np.ndim(kt) != 1:
        raise ParameterError(
            f"kt must be a 1-D sequence of K_T(J) polynomial coefficients in increasing "
            f"powers of J, got {kt!r}"
        )
    arr = check_finite("kt", kt)
    if arr.size == 0:
        raise ParameterError("kt must hold at least one coefficient, got an empty sequence")
    if arr[0] <= 0.0:
        raise ParameterError(
            f"kt[0] = K_T(0), the bollard thrust coefficient, must be > 0, got {float(arr[0])!r}"
        )
    return tuple(float(k) for k in arr)


def _open_water(u, n, diameter, kt, wake_fraction, density):
    """Open-water thrust ``T`` [N] with ``dT/du`` [N s/m] and ``dT/dn`` [N s].

    Term ``j`` of ``rho D^4 K_T(J) n|n|`` is ``rho D^4 k_j a^j sgn(n)^(j-1) |n|^(2-j)``
    with ``a = (1 - w) u / D``. This is exact for ``n != 0``, and terms with ``j >= 1``
    are set to 0 at ``n = 0`` (see the module notes).
    """
    a = (1.0 - wake_fraction) * u / diameter  # [1/s], so J = a / n
    da_du = (1.0 - wake_fraction) / diameter  # [1/m]
    s = np.sign(n)
    m = np.abs(n)
    moving = n != 0
    m_safe = np.where(moving, m, 1.0)  # avoids 0**negative; masked out below
    shape = np.broadcast(a, n).shape
    T = np.zeros(shape)
    dT_du = np.zeros(shape)
    dT_dn = np.zeros(shape)
    for j, k in enumerate(kt):
        if k == 0.0:
            continue
        if j == 0:  # bollard term k0 n|n|
            T = T + k * n * m
            dT_dn = dT_dn + 2.0 * k * m
        elif j == 1:  # k1 a |n|; d|n|/dn = sgn(n), 0 at n = 0 (mean of one-sided slopes)
            T = T + k * a * m
            dT_du = dT_du + k * da_du * m
            dT_dn = dT_dn + k * a * s
        else:  # k_j a^j sgn^(j-1) |n|^(2-j): no limit at n = 0 when u != 0; 0 there
            sj = s ** (j - 1)
            T = T + np.where(moving, k * a**j * sj * m_safe ** (2 - j), 0.0)
            dT_du = dT_du + np.where(
                moving, k * j * a ** (j - 1) * da_du * sj * m_safe ** (2 - j), 0.0
            )
            dT_dn = dT_dn + np.where(moving, k * (2 - j) * a**j * s**j * m_safe ** (1 - j), 0.0)
    scale = density * diameter**4  # [kg/m]
    return scale * T, scale * dT_du, scale * dT_dn


@numba.njit(cache=True)
def open_water_kernel(params, a, n):
    """Open-water thrust ``rho D^4 K_T(J) n|n|`` [N] for the inflow ``a = (1 - w) v / D``.

    ``a`` [1/s] makes ``J = a / n``; the expanded form of :func:`_open_water` keeps
    ``n = 0`` finite. ``params`` is :attr:`Propeller.kernel_params`:
    ``(D, 1 - w, 1 - t, rho, k_0, k_1, ...)`` (only ``D``, ``rho`` and the ``k_j`` are
    read here); ``n`` [1/s].
    """
    d = params[0]
    m = abs(n)
    s = 1.0 if n > 0 else -1.0 if n < 0 else 0.0
    total = 0.0
    for j in range(params.size - 4):
        k = params[4 + j]
        if k == 0.0:
            continue
        if j == 0:
            total += k * n * m
        elif j == 1:
            total += k * a * m
        elif n != 0.0:
            total += k * a**j * s ** (j - 1) * m ** (2 - j)
    return params[3] * d**4 * total


@numba.njit(cache=True)
def net_thrust_kernel(params, u, n):
    """Net thrust ``(1 - t) rho D^4 K_T(J) n|n|`` [N] at one speed and shaft speed.

    The compiled twin of :meth:`Propeller.net_thrust` for the simulation engine, in
    the same expanded form (see :func:`_open_water`). ``params`` is
    :attr:`Propeller.kernel_params`: ``(D, 1 - w, 1 - t, rho, k_0, k_1, ...)``;
    ``u`` [m/s], ``n`` [1/s].
    """
    return params[2] * open_water_kernel(params, params[1] * u / params[0], n)


#: The methods and properties that make a propeller's thrust: the engine computes them
#: from :attr:`Propeller.kernel_params`, so a subclass that overrides one is not compiled.
_THRUST_MEMBERS = ("kernel_params", "kt_at", "_inputs", "_forces", "thrust", "net_thrust")


def engine_computes_its_thrust(propeller) -> bool:
    """Whether the engine's compiled thrust (:func:`net_thrust_kernel` on
    :attr:`Propeller.kernel_params`) is ``propeller``'s own: a :class:`Propeller` whose
    subclass, if any, overrides none of the members that make its thrust, and whose
    instance sets none of them. Otherwise (a derated subclass, a duck-typed object)
    only its own Python methods know it."""
    kind = type(propeller)
    own = getattr(propeller, "__dict__", {})
    return isinstance(propeller, Propeller) and all(
        getattr(kind, name) is getattr(Propeller, name) and name not in own
        for name in _THRUST_MEMBERS)


def require_plain_propeller(propeller, who: str, instead: str) -> None:
    """Refuse a propeller whose thrust is its own (:func:`engine_computes_its_thrust`)
    where ``who`` (a sentence's subject: "the engine") would compute a plain one from
    its parameters; ``instead`` says what to do."""
    if not engine_computes_its_thrust(propeller):
        raise ParameterError(
            f"the propeller is a {type(propeller).__name__} with a thrust of its own, not a "
            f"plain fuzzyship.Propeller: {who} computes a shaft speed's thrust from a "
            "Propeller's parameters (diameter, K_T, wake fraction, thrust deduction), so "
            f"it would not run this one's net_thrust. {instead}")


@dataclass(frozen=True)
class Propeller:
    """A fixed-pitch propeller with an open-water ``K_T(J)`` polynomial.

    Parameters
    ----------
    diameter : float
        Propeller diameter ``D`` [m]; > 0.
    kt : sequence of float
        Coefficients ``k_0, k_1, ...`` of ``K_T(J) = sum_j k_j J**j`` in increasing
        powers of ``J`` [-], e.g. ``(0.527, -0.455)``. Must not be empty, and
        ``k_0 = K_T(0)`` (bollard pull) must be > 0. Stored as a tuple of floats.
    wake_fraction : float
        Taylor wake fraction ``w`` [-], ``0 <= w < 1``; the propeller sees the inflow
        ``(1 - w) u``.
    thrust_deduction : float
        Thrust deduction ``t`` [-], ``0 <= t < 1``; the hull feels ``(1 - t) T``.
    water_density : float
        ``rho`` [kg/m^3]; > 0.
    max_shaft_speed : float or None
        Largest ``|n|`` [1/s] (rev/s), or None for no limit. :meth:`thrust` and the
        other force methods refuse larger ``|n|`` with
        :class:`~fuzzyship.errors.DomainError`, as does :meth:`shaft_speed_for` if
        the thrust asked for needs one. A programme ``n(t)`` given to
        :meth:`thrust_function` as a callable is saturated to it instead (like the
        shaft-speed command saturation of MSS ``container.m``).

    Notes
    -----
    The thrust is ``T = rho D^4 K_T(J) n|n|`` with ``J = (1 - w) u / (n D)``, evaluated
    in expanded form so that it is defined at ``n = 0``. The module docstring covers
    this and the astern convention. Sources: Son & Nomoto (1981); Fossen, MSS
    ``container.m``.

    Examples
    --------
    >>> prop = container_ship_propeller()
    >>> n = rpm_to_rev_per_s(120.0)
    >>> float(prop.net_thrust(12.0, n)) > 0
    True
    """

    diameter: float
    kt: tuple[float, ...]
    wake_fraction: float = 0.0
    thrust_deduction: float = 0.0
    water_density: float = 1025.0
    max_shaft_speed: float | None = None

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "diameter", check_positive("diameter", self.diameter))
        set_(self, "kt", _check_kt(self.kt))
        set_(self, "wake_fraction", _check_fraction("wake_fraction", self.wake_fraction, "w"))
        set_(
            self,
            "thrust_deduction",
            _check_fraction("thrust_deduction", self.thrust_deduction, "t"),
        )
        set_(self, "water_density", check_positive("water_density", self.water_density))
        if self.max_shaft_speed is not None:
            set_(self, "max_shaft_speed", check_positive("max_shaft_speed", self.max_shaft_speed))

    # -- helpers ---------------------------------------------------------------------

    @property
    def degree(self) -> int:
        """Degree of the ``K_T`` polynomial, ignoring trailing zero coefficients."""
        return max((j for j, k in enumerate(self.kt) if k != 0.0), default=0)

    @property
    def kernel_params(self) -> np.ndarray:
        """``(D, 1 - w, 1 - t, rho, k_0, k_1, ...)``, read by :func:`net_thrust_kernel`."""
        arr = np.array([self.diameter, 1.0 - self.wake_fraction, 1.0 - self.thrust_deduction,
                        self.water_density, *self.kt])
        arr.flags.writeable = False
        return arr

    def kt_at(self, J):
        """Open-water thrust coefficient ``K_T(J)`` [-] at advance ratios ``J`` [-]."""
        J = check_finite("J", J)
        return np.polynomial.polynomial.polyval(J, self.kt)

    def _inputs(self, u, n):
        u = check_finite("u", u)
        n = check_finite("n", n)
        within_max_shaft_speed(n, self.max_shaft_speed)
        return u, n

    def _forces(self, u, n):
        u, n = self._inputs(u, n)
        return _open_water(u, n, self.diameter, self.kt, self.wake_fraction, self.water_density)

    # -- forces ----------------------------------------------------------------------

    def advance_ratio(self, u, n) -> np.ndarray:
        """Advance ratio ``J = (1 - w) u / (n D)`` [-].

        Parameters
        ----------
        u : array_like
            Surge speed [m/s].
        n : array_like
            Shaft speed [1/s] (rev/s); broadcast against ``u``.

        Returns
        -------
        numpy.ndarray
            ``J`` [-]. At ``n = 0`` it is ``±inf`` (``u != 0``) or ``nan`` (``u = 0``);
            :meth:`thrust` does not need ``J`` and stays finite there.
        """
        u, n = self._inputs(u, n)
        with np.errstate(divide="ignore", invalid="ignore"):
            return (1.0 - self.wake_fraction) * u / (n * self.diameter)

    def thrust(self, u, n) -> np.ndarray:
        """Open-water propeller thrust ``T = rho D^4 K_T(J) n|n|`` [N].

        Parameters
        ----------
        u : array_like
            Surge speed [m/s]; any sign.
        n : array_like
            Shaft speed [1/s] (rev/s); any sign, negative is astern. Broadcast
            against ``u``.

        Returns
        -------
        numpy.ndarray
            Thrust [N], of the broadcast shape. It is finite everywhere and 0 at
            ``n = 0``; for a linear ``K_T`` it is also continuous (module notes).

        Raises
        ------
        DomainError
            If ``|n|`` exceeds :attr:`max_shaft_speed` by more than
            :data:`SHAFT_SPEED_SLACK` of it (within that, ``n`` is taken as given).
        """
        return self._forces(u, n)[0]

    def net_thrust(self, u, n) -> np.ndarray:
        """Net surge force on the hull, ``(1 - t) T`` [N], at :meth:`thrust`'s arguments.

        Parameters
        ----------
        u : array_like
            Surge speed [m/s]; any sign.
        n : array_like
            Shaft speed [1/s] (rev/s); any sign, negative is astern. Broadcast
            against ``u``.
        """
        return (1.0 - self.thrust_deduction) * self._forces(u, n)[0]

    def dthrust_du(self, u, n) -> np.ndarray:
        """Partial derivative of the *net* thrust with respect to surge speed [N s/m].

        ``(1 - t) rho D^4 sum_j j k_j a^(j-1) (1 - w)/D sgn(n)^(j-1) |n|^(2-j)``, with
        ``a = (1 - w) u / D``. For the linear container-ship ``K_T`` it is
        ``(1 - t) rho D^3 k1 (1 - w) |n|``. At ``n = 0`` it is 0, because the thrust
        is 0 along the whole line ``n = 0``.

        Parameters
        ----------
        u : array_like
            Surge speed [m/s]; any sign.
        n : array_like
            Shaft speed [1/s] (rev/s); any sign, negative is astern. Broadcast
            against ``u``.
        """
        return (1.0 - self.thrust_deduction) * self._forces(u, n)[1]

    def dthrust_dn(self, u, n) -> np.ndarray:
        """Partial derivative of the *net* thrust with respect to shaft speed [N s].

        ``(1 - t) rho D^4 sum_j (2 - j) k_j a^j sgn(n)^j |n|^(1-j)``, with
        ``a = (1 - w) u / D``; per revolution per second (``rpm_to_rev_per_s(1.0)``
        times it is the derivative per rpm). At ``n = 0`` with ``u != 0`` the thrust
        has a kink (the ``k1 a |n|`` term), so there is no derivative; the mean of the
        two one-sided slopes is returned, which is 0.

        Parameters
        ----------
        u : array_like
            Surge speed [m/s]; any sign.
        n : array_like
            Shaft speed [1/s] (rev/s); any sign, negative is astern. Broadcast
            against ``u``.
        """
        return (1.0 - self.thrust_deduction) * self._forces(u, n)[2]

    # -- inverse ---------------------------------------------------------------------

    def shaft_speed_for(self, u, net_thrust) -> np.ndarray:
        """Shaft speed [1/s] (rev/s) that gives ``net_thrust`` [N] at surge speed ``u``.

        Parameters
        ----------
        u : array_like
            Surge speed [m/s].
        net_thrust : array_like
            Net thrust ``(1 - t) T`` wanted [N]; broadcast against ``u``.

        Returns
        -------
        numpy.ndarray
            ``n`` with ``net_thrust(u, n) == net_thrust``. Its sign is that of the
            thrust (the shaft turns the way it pushes), and it is 0 for zero thrust.

        Raises
        ------
        DomainError
            If no shaft speed of that sign gives the thrust (only possible for a
            ``K_T`` of degree >= 2), or if the one found exceeds
            :attr:`max_shaft_speed` by more than :data:`SHAFT_SPEED_SLACK` of it.

        Notes
        -----
        Writing ``x = 1/|n|`` [s], ``s = sgn(T)`` and ``tau = |T| / (rho D^4)``, the
        thrust equation becomes the polynomial equation
        ``P(x) = K_T(s a x) - tau x^2 = 0`` with ``P(0) = k0 > 0``. Its smallest
        positive root is taken: the one with the smallest ``|J| = |a| x``, on the
        branch that runs out to bollard pull. A linear ``K_T`` gives a quadratic with
        exactly one positive root, which is solved in closed form (without
        cancellation). Any other degree is solved from the polynomial's roots,
        polished with :func:`scipy.optimize.brentq`. The same root can come out for
        several shaft speeds: with ``u > 0``, a small ``n > 0`` can also give a
        negative thrust (``K_T < 0``, a propeller braking like a turbine). This
        inverse returns the astern root instead.
        """
        u = check_finite("u", u)
        net = check_finite("net_thrust", net_thrust)
        u, net = np.broadcast_arrays(u, net)
        tau_signed = net / ((1.0 - self.thrust_deduction) * self.water_density * self.diameter**4)
        s = np.sign(tau_signed)
        tau = np.abs(tau_signed)  # [1/s^2]
        a = (1.0 - self.wake_fraction) * u / self.diameter  # [1/s]
        k0 = self.kt[0]
        if self.degree <= 1:
            # k0 m^2 + b m - tau = 0 for m = |n| = 1/x, with b = k1 s a; the roots'
            # product is -tau/k0 < 0, so exactly one is positive
            b = (self.kt[1] if len(self.kt) > 1 else 0.0) * s * a
            root = np.sqrt(b * b + 4.0 * k0 * tau)
            with np.errstate(divide="ignore", invalid="ignore"):
                m = np.where(b >= 0.0, 2.0 * tau / (b + root), (root - b) / (2.0 * k0))
            n = np.where(tau == 0.0, 0.0, s * m)
        else:
            n = np.empty(u.shape)
            for idx in np.ndindex(u.shape):
                n[idx] = self._solve_general(
                    float(s[idx]), float(a[idx]), float(tau[idx]), float(u[idx]), float(net[idx])
                )
        nmax = self.max_shaft_speed
        # as within_max_shaft_speed: a hair beyond the limit (a thrust made at it, an
        # optimiser's round-off) is returned as it is
        beyond = None if nmax is None else np.abs(n) > nmax * (1.0 + SHAFT_SPEED_SLACK)
        if nmax is not None and np.any(beyond):
            k = np.unravel_index(int(np.argmax(beyond)), n.shape) if n.ndim else ()
            raise DomainError(
                f"net thrust {float(net[k])!r} N at u = {float(u[k])!r} m/s needs shaft speed "
                f"{float(n[k])!r} rev/s ({rev_per_s_to_rpm(float(n[k]))!r} rpm), beyond "
                f"max_shaft_speed = {nmax!r} rev/s ({rev_per_s_to_rpm(nmax)!r} rpm)"
            )
        return n

    def _solve_general(self, s, a, tau, u, net) -> float:
        """Smallest positive root of ``K_T(s a x) - tau x^2`` as ``n = s / x``."""
        if tau == 0.0:
            return 0.0
        coeffs = np.array([k * (s * a) ** j for j, k in enumerate(self.kt)])
        coeffs = np.pad(coeffs, (0, max(0, 3 - len(coeffs))))
        coeffs[2] -= tau
        poly = np.polynomial.Polynomial(coeffs).trim()
        roots = poly.roots()
        real = roots.real[(np.abs(roots.imag) <= 1e-9 * np.maximum(1.0, np.abs(roots)))]
        real = real[real > 0.0]
        if real.size == 0:
            raise DomainError(
                f"no shaft speed of sign {int(s):+d} gives net thrust {net!r} N at u = {u!r} m/s "
                f"with K_T coefficients {self.kt}"
            )
        x = float(real.min())
        lo, hi = x * (1.0 - 1e-6), x * (1.0 + 1e-6)
        if poly(lo) * poly(hi) < 0.0:  # simple root: polish
            x = optimize.brentq(poly, lo, hi, xtol=1e-15 * x, rtol=4 * np.finfo(float).eps)
        return s / x

    # -- simulation ------------------------------------------------------------------

    def thrust_function(self, n_of_t) -> PropellerThrust:
        """Wrap a shaft-speed programme into a net-thrust callable ``f(t, u)`` [N].

        Parameters
        ----------
        n_of_t : float or callable
            Shaft speed [1/s] (rev/s): a constant, a function ``t -> n`` of time [s], or
            a feedback law ``(t, u) -> n`` of time and speed [m/s] (a callable with two
            required positional arguments). Use :func:`rpm_to_rev_per_s` for rpm.

        Returns
        -------
        PropellerThrust
            ``f(t, u) = net_thrust(u, n(t))`` [N] (``n(t, u)`` for a law). This is the
            state-feedback thrust
            callable a surge model's ``simulate`` accepts: the thrust depends on the
            speed, so it is not a function of time alone.

        Raises
        ------
        ParameterError
            If ``n_of_t`` is neither a finite real number nor a callable, or is a
            constant with ``|n|`` beyond ``max_shaft_speed`` by more than
            :data:`SHAFT_SPEED_SLACK` of it (often rpm passed as rev/s).

        Notes
        -----
        A callable programme is *saturated* to ``±max_shaft_speed`` when it is
        evaluated, as MSS ``container.m`` saturates the shaft-speed command, so that
        a step or ramp command can be given without clipping it first.
        """
        return PropellerThrust(self, n_of_t)


@dataclass(frozen=True)
class PropellerThrust:
    """Net thrust ``f(t, u)`` [N] of a :class:`Propeller` run by a shaft-speed programme.

    Build it with :meth:`Propeller.thrust_function`. Calling it has no side effects.
    It can be pickled when the programme can (a constant always can).

    Attributes
    ----------
    propeller : Propeller
        The propeller.
    shaft_speed : float or callable
        Constant shaft speed [1/s] (rev/s), a callable ``t -> n``, or a feedback law
        ``(t, u) -> n`` (two required positional arguments).
    feedback : bool
        Whether ``shaft_speed`` is a law of time and speed (found from its signature).
    """

    propeller: Propeller
    shaft_speed: float | Callable
    feedback: bool = field(init=False, default=False)

    def __post_init__(self):
        if not isinstance(self.propeller, Propeller):
            raise ParameterError(f"propeller must be a Propeller, got {self.propeller!r}")
        n = self.shaft_speed
        if callable(n):
            object.__setattr__(self, "feedback", takes_speed(n))
            return
        if isinstance(n, bool) or not isinstance(n, (int, float, np.integer, np.floating)):
            raise ParameterError(
                f"n_of_t must be a shaft speed [rev/s], a callable t -> n or a feedback law "
                f"(t, u) -> n, got {n!r}"
            )
        if not math.isfinite(n):
            raise ParameterError(f"n_of_t must be finite, got {n!r}")
        within_max_shaft_speed(float(n), self.propeller.max_shaft_speed,
                               "constant shaft speed n_of_t =", ParameterError)
        object.__setattr__(self, "shaft_speed", float(n))

    def shaft_speed_at(self, t, u=None):
        """Shaft speed [1/s] at time ``t`` [s] (and speed ``u`` [m/s], for a feedback
        law), saturated to ``±max_shaft_speed``."""
        n = self.shaft_speed
        if not callable(n):
            return n
        if self.feedback and u is None:
            raise ParameterError("the shaft speed is a feedback law n(t, u): give the speed "
                                 "u [m/s] too")
        value = n(t, u) if self.feedback else n(t)
        what = "shaft-speed law" if self.feedback else "shaft-speed programme"
        when = float(np.ravel(t)[0]) if np.size(t) else t  # the first of a batch's times
        try:
            arr = check_real("its value", value)
        except ParameterError as exc:
            raise LawValueError(f"{what} returned {value!r} at t = {when!r} s, not a number: "
                                f"{exc}") from None
        if not np.all(np.isfinite(arr)):
            bad = np.ravel(arr)[~np.isfinite(np.ravel(arr))]
            raise LawValueError(f"{what} returned a non-finite value {float(bad[0])!r} "
                                f"[rev/s] at t = {when!r} s")
        nmax = self.propeller.max_shaft_speed
        if nmax is None:
            return arr
        if np.any(np.abs(arr) >= RPM_SLIP * nmax):  # held at the limit, it runs on
            bad = float(np.ravel(arr)[np.argmax(np.abs(np.ravel(arr)))])
            warnings.warn(
                f"{what} returned {bad!r} rev/s at t = {when!r} s, {RPM_SLIP:g} or more "
                f"times max_shaft_speed = {nmax!r} rev/s ({rev_per_s_to_rpm(nmax)!r} rpm), "
                "and is held at the limit: if it is in rpm, convert it with "
                "rpm_to_rev_per_s (n is in rev/s)", UnitsWarning, stacklevel=2)
        return np.clip(arr, -nmax, nmax)

    def __call__(self, t, u):
        """Net thrust [N] at time ``t`` [s] and surge speed ``u`` [m/s]."""
        return self.propeller.net_thrust(u, self.shaft_speed_at(t, u))


def takes_speed(f) -> bool:
    """Whether a shaft-speed callable is a feedback law ``(t, u) -> n``: it has two
    required positional arguments. A second argument with a default is not the speed
    (the ``lambda t, k=k: ...`` of a loop binds one), and a callable whose signature
    cannot be read, or that takes ``*args``, is a programme ``t -> n`` (an
    ``np.vectorize`` is judged by the function it wraps)."""
    f = getattr(f, "pyfunc", f) if isinstance(f, np.vectorize) else f
    try:
        params = inspect.signature(f).parameters.values()
    except (TypeError, ValueError):
        return False
    positional = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    return sum(1 for p in params
               if p.kind in positional and p.default is inspect.Parameter.empty) >= 2


def container_ship_propeller() -> Propeller:
    """The propeller of the Son & Nomoto (1981) container ship, as in MSS ``container.m``.

    Returns
    -------
    Propeller
        ``D = 6.533 m``, ``K_T = 0.527 - 0.455 J``, ``w = 0.184``, ``t = 0.175``,
        ``rho = 1025 kg/m^3`` and ``max_shaft_speed = 160 rpm = 8/3 rev/s``.

    Notes
    -----
    ``container.m`` works in Son & Nomoto's non-dimensional variables. It turns the
    shaft speed back into rev/s (``n = x(10)/60``, with the state in rpm) before it
    forms ``J = u_P U/(n D)`` and ``T' = 2 D^4/(U^2 L^2) K_T n|n|``, so in SI units
    ``T = rho D^4 K_T n|n|`` with ``n`` in rev/s. In straight-ahead motion
    (``v = r = 0``), ``u_P = 1 - w``. The hull resistance of the same model is
    ``R = -(rho/2) L^2 X'_uu u^2`` with ``L = 175 m`` and ``X'_uu = -0.0004226``, i.e.
    ``R = 6632.8 u^2`` N. Balancing it against the net thrust gives steady speeds of
    about 7.33, 12.57 and 16.75 m/s at 70, 120 and 160 rpm.

    References
    ----------
    Son, K.H. & Nomoto, K. (1981), "On the coupled motion of steering and rolling of a
    high speed container ship"; Fossen, MSS toolbox, ``container.m``.
    """
    return Propeller(
        diameter=6.533,
        kt=(0.527, -0.455),
        wake_fraction=0.184,
        thrust_deduction=0.175,
        water_density=1025.0,
        max_shaft_speed=rpm_to_rev_per_s(160.0),
    )
