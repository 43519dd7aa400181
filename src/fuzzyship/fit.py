r"""Hull resistance and mass from speed trials: output-error least squares on the ODE.

A speed trial records the surge speed ``u`` [m/s] of a ship against time ``t`` [s],
together with either the net thrust ``T`` [N] or the shaft speed ``n`` [rev/s] of a
known :class:`~fuzzyship.propulsion.Propeller`. :func:`fit_trial` finds the resistance
curve ``R(u)`` and, unless it is given, the total mass ``m`` (added mass included) of

.. math::  m \frac{du}{dt} = T(t, u) - R(u)

that make the *simulated* speed match the recorded one, in the least-squares sense
(output error). The noisy speed is never differentiated. ``docs/fit.md`` gives the
method, the confidence intervals and what the data can and cannot identify.

This module computes only: it reads no file and prints nothing. CSV trial records are
read by :mod:`fuzzyship.records`, which returns the :class:`TrialRun` records defined
here.

Glossary
--------
=====  ================================================  =================
t      time                                              [s]
u      surge speed through the water                     [m/s]
T      net thrust on the hull, ``(1 - t_d) T_open``       [N]
n      shaft speed                                       [rev/s]
R      hull resistance                                   [N]
m      total mass, surge added mass included             [kg]
c, l   power-law coefficient and exponent, ``R = c u|u|^(l-1)``  [N (s/m)^l], [-]
c_k    odd-polynomial coefficients, ``R = sum c_k u|u|^(k-1)``  [N (s/m)^k]
=====  ================================================  =================
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy import integrate, optimize, stats

from .curves import PolynomialResistance, PowerLaw, ResistanceCurve
from .errors import (
    ParameterError,
    UnitsWarning,
    check_positive,
    check_real,
    did_you_mean,
    join,
    warn_at_caller,
    warn_deprecated,
)
from .propulsion import (
    RPM_DEPRECATED,
    Propeller,
    net_thrust_kernel,
    require_plain_propeller,
    rpm_to_rev_per_s,
    within_max_shaft_speed,
)

__all__ = [
    "LAWS",
    "MIN_EXTRA_SAMPLES",
    "LONG_RUN",
    "COARSE_SAMPLING",
    "MAX_RELATIVE_ERROR",
    "MAX_NOISE_RATIO",
    "NOISE_FLOOR",
    "MAX_NOISE_ORDER",
    "MAX_CORRELATION",
    "CORRELATION_NOTE",
    "UNEVEN_SAMPLING",
    "parameter_in_units",
    "sample_noise",
    "TrialRun",
    "TrialFit",
    "fit_trial",
    "simulate_run",
]

#: Resistance laws :func:`fit_trial` can fit.
LAWS = ("power", "quadratic", "polynomial")

#: Fitted speed samples needed beyond the number of free parameters.
MIN_EXTRA_SAMPLES = 10

#: Fewest samples in one run (two intervals).
MIN_RUN_SAMPLES = 3

#: A run longer than this [s], sampled more coarsely than :data:`COARSE_SAMPLING` [s]
#: (the median interval), warns that its times may be in milliseconds
#: (:class:`~fuzzyship.errors.UnitsWarning`): a trial run lasts minutes and its log
#: samples every second or so, and times a thousand times too long leave a fit whose
#: mass is a thousand times the ship's, with the same residual.
LONG_RUN = 3.0 * 3600.0
COARSE_SAMPLING = 30.0

# Bounds of the power-law exponent while fitting [-]: wide enough for any hull, and
# they keep a wild trial step from overflowing the integrator.
_EXPONENT_BOUNDS = (0.5, 6.0)
# The fitted mass may move this factor either way from its starting estimate.
_MASS_FACTOR = 1e3

#: Evaluations [-] the least-squares solver may take (the most a progress bar counts).
MAX_NFEV = 200

#: Right-hand sides [-] one run's simulation in the fit may take, a base and so many per
#: sample (a noisy input is a kink at every sample), before its trial point counts as
#: one the data cannot have come from (a large residual): parameters that make the ODE
#: stiff otherwise kept the explicit solver busy for many minutes.
_FIT_CALLS, _FIT_CALLS_PER_SAMPLE = 40_000, 400


class _Stiff(Exception):
    """A run's simulation used its budget of right-hand sides (:data:`_FIT_CALLS`)."""


# Integration tolerances of the trajectory (relative, and absolute per m/s of speed
# scale); the sensitivities are not error-controlled beyond rtol (see docs/fit.md).
_RTOL = 1e-9
_ATOL = 1e-10


# -- trial records ----------------------------------------------------------------


def _finite_series(name: str, value) -> np.ndarray:
    """``value`` as a 1-D float array with every sample finite, or ParameterError."""
    arr = np.array(check_real(name, value))  # its error says what is wrong (a bool, text)
    if arr.ndim != 1:
        raise ParameterError(
            f"{name} must be a 1-D array of samples, got an array of shape {arr.shape}"
        )
    bad = ~np.isfinite(arr)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise ParameterError(
            f"{name}[{k}] = {float(arr[k])!r}; every sample must be a finite number "
            f"(remove or fill the {int(bad.sum())} non-finite sample(s))"
        )
    return arr


def _samples(name: str, value, n: int, time_name: str) -> np.ndarray:
    """A series of ``n`` samples; a scalar is held over the whole run."""
    if _is_number(value):
        arr = _finite_series(name, [value])
        return np.full(n, arr[0])
    arr = _finite_series(name, value)
    if arr.size != n:
        raise ParameterError(
            f"{name} has {arr.size} samples but {time_name} has {n}; give one value per "
            "time (or a single number for a constant)"
        )
    return arr


def _readonly(arr):
    if arr is not None:
        arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class TrialRun:
    """One recorded run of a speed trial, in SI units.

    Parameters
    ----------
    time : array_like
        Sample times [s], strictly increasing, at least 3 samples.
    speed : array_like
        Measured surge speed [m/s] at those times.
    thrust : array_like or float, optional
        Net thrust on the hull [N] at those times, or one number for a constant
        (0 for a coast-down). Give exactly one of ``thrust`` and ``shaft_speed``.
    shaft_speed : array_like or float, optional
        Shaft speed [rev/s] at those times (or a constant); the thrust is then that
        of a propeller at the *simulated* speed. Use
        :func:`~fuzzyship.propulsion.rpm_to_rev_per_s` for rpm.
    name : str, optional
        A label for messages and plots, such as the file it came from.

    Notes
    -----
    Between samples the input (thrust or shaft speed) is joined linearly, as is done
    when the run is simulated (:func:`simulate_run`). Arrays are copied and made
    read-only.
    """

    time: np.ndarray
    speed: np.ndarray
    thrust: np.ndarray | None = None
    shaft_speed: np.ndarray | None = None
    name: str | None = None

    def __post_init__(self):
        label = f"run {self.name!r}: " if self.name is not None else ""
        t = _finite_series(f"{label}time", self.time)
        if t.size < MIN_RUN_SAMPLES:
            raise ParameterError(
                f"{label}time has {t.size} samples; a run needs at least {MIN_RUN_SAMPLES}"
            )
        steps = np.diff(t)
        if np.any(steps <= 0):
            k = int(np.argmax(steps <= 0)) + 1
            raise ParameterError(
                f"{label}time must be strictly increasing, but time[{k}] = {float(t[k])!r} s "
                f"follows time[{k - 1}] = {float(t[k - 1])!r} s"
            )
        duration, interval = float(t[-1] - t[0]), float(np.median(steps))
        if duration > LONG_RUN and interval > COARSE_SAMPLING:
            warn_at_caller(
                f"{label}time spans {duration:.4g} s ({duration / 3600:.3g} h) with a "
                f"sample every {interval:.3g} s (median): a trial run lasts minutes and a "
                "log samples every second or so; if the times are in milliseconds, divide "
                "them by 1000 (in a CSV, name the column t_ms), or the fitted mass comes "
                "out a thousand times the ship's", UnitsWarning)
        u = _samples(f"{label}speed", self.speed, t.size, "time")
        if (self.thrust is None) == (self.shaft_speed is None):
            given = "both" if self.thrust is not None else "neither"
            raise ParameterError(
                f"{label}give exactly one of thrust [N] and shaft_speed [rev/s], got {given}"
            )
        thrust = shaft = None
        if self.thrust is not None:
            thrust = _samples(f"{label}thrust", self.thrust, t.size, "time")
        else:
            shaft = _samples(f"{label}shaft_speed", self.shaft_speed, t.size, "time")
        set_ = object.__setattr__
        set_(self, "time", _readonly(t))
        set_(self, "speed", _readonly(u))
        set_(self, "thrust", _readonly(thrust))
        set_(self, "shaft_speed", _readonly(shaft))
        if self.name is not None:
            set_(self, "name", str(self.name))

    @property
    def uses_propeller(self) -> bool:
        """True if the run records shaft speed (thrust through a propeller)."""
        return self.shaft_speed is not None

    def __repr__(self):
        kind = "shaft_speed" if self.uses_propeller else "thrust"
        return (f"TrialRun(name={self.name!r}, {self.time.size} samples over "
                f"[{self.time[0]:g}, {self.time[-1]:g}] s, {kind})")


# -- simulation -------------------------------------------------------------------


def _input_at(t: float, times: np.ndarray, values: np.ndarray) -> float:
    """The recorded input joined linearly between samples (held beyond the ends)."""
    return float(np.interp(t, times, values))


def _check_fit_propeller(propeller, why: str) -> None:
    """A plain :class:`Propeller`: the fit computes its thrust from its parameters
    (:func:`~fuzzyship.propulsion.net_thrust_kernel`), as the engine does."""
    if not isinstance(propeller, Propeller):
        raise ParameterError(f"{why}propeller must be a Propeller, got {propeller!r}")
    require_plain_propeller(propeller, f"{why}the fit",
                            "Record the thrust it gives instead (thrust=)")


def simulate_run(run: TrialRun, curve: ResistanceCurve, mass: float, *, u0=None,
                 propeller: Propeller | None = None, times=None) -> np.ndarray:
    """Speed [m/s] of ``m du/dt = T(t, u) - R(u)`` driven by a run's recorded input.

    Parameters
    ----------
    run : TrialRun
        The run whose thrust or shaft speed drives the model.
    curve : ResistanceCurve
        Hull resistance ``R(u)`` [N].
    mass : float
        Total mass ``m`` [kg], added mass included.
    u0 : float, optional
        Initial speed [m/s] at ``run.time[0]``; the first speed sample by default.
    propeller : Propeller, optional
        Needed when the run records shaft speed: ``T = propeller.net_thrust(u, n(t))``.
    times : array_like, optional
        Output times [s], inside ``[run.time[0], run.time[-1]]``; the sample times
        by default.

    Returns
    -------
    numpy.ndarray
        The simulated speed at ``times`` [m/s].

    Notes
    -----
    The input is joined linearly between samples. The integrator is
    :func:`scipy.integrate.solve_ivp` (DOP853, ``rtol = 1e-9``), the same settings
    the fit uses.
    """
    if not isinstance(run, TrialRun):
        raise ParameterError(f"run must be a TrialRun, got {run!r}")
    mass = check_positive("mass", mass)
    if run.uses_propeller:
        _check_fit_propeller(propeller, f"run {run.name!r} records shaft speed, so ")
    t_out = run.time if times is None else _finite_series("times", times)
    if np.any(np.diff(t_out) <= 0) or t_out[0] < run.time[0] or t_out[-1] > run.time[-1]:
        raise ParameterError(
            f"times must increase strictly inside the run's [{run.time[0]!r}, "
            f"{run.time[-1]!r}] s"
        )
    start = float(run.speed[0]) if u0 is None else float(_finite_series("u0", [u0])[0])
    tt = run.time
    if run.uses_propeller:
        params = np.asarray(propeller.kernel_params)
        nn = run.shaft_speed

        def thrust(t, u):
            return net_thrust_kernel(params, u, _input_at(t, tt, nn))
    else:
        ff = run.thrust

        def thrust(t, u):
            return _input_at(t, tt, ff)

    def rhs(t, y):
        return [(thrust(t, y[0]) - float(curve(y[0]))) / mass]

    scale = max(1.0, float(np.max(np.abs(run.speed))))
    sol = integrate.solve_ivp(rhs, (float(tt[0]), float(t_out[-1])), [start], method="DOP853",
                              t_eval=t_out, rtol=_RTOL, atol=_ATOL * scale)
    if not sol.success:  # pragma: no cover - a diverging model is refused earlier
        raise ParameterError(f"simulating run {run.name!r} failed: {sol.message}")
    return sol.y[0]


# -- the fit result ---------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class TrialFit:
    """Result of :func:`fit_trial`.

    Attributes
    ----------
    curve : ResistanceCurve
        The fitted resistance: a :class:`~fuzzyship.curves.PowerLaw` for laws
        ``"power"`` and ``"quadratic"``, a
        :class:`~fuzzyship.curves.PolynomialResistance` for ``"polynomial"``.
    mass : float
        Total mass [kg] (fitted, or the one given).
    law : str
        The law fitted.
    parameters : dict
        Every *free* parameter, name -> value, in SI units: ``coefficient`` [N (s/m)^l]
        and ``exponent`` [-] (power law), ``coefficient`` (quadratic), ``c1`` ... ``cK``
        [N (s/m)^k] (polynomial), ``mass`` [kg] when fitted, ``u0[i]`` [m/s] when the
        initial speeds are fitted.
    standard_errors : dict
        Name -> standard error, from the linearised covariance (``inf`` for a
        parameter the data do not identify).
    confidence_intervals : dict
        Name -> ``(low, high)``, the linearised asymptotic interval at level
        :attr:`confidence`: value ± t-quantile × standard error.
    confidence : float
        Level [-] of the intervals (0.95 by default).
    covariance : numpy.ndarray
        Covariance of the free parameters, in the order of :attr:`parameter_names`,
        ``k s^2 (J^T J)^-1`` mapped to SI parameters (read-only; ``k`` as for
        :attr:`effective_samples`, 1 for white noise); entry ``(i, j)`` is in
        [unit_i unit_j], the product of the two parameters' SI units.
    parameter_names : tuple of str
    residual : float
        Root-mean-square speed residual over every fitted sample [m/s].
    run_residuals : tuple of float
        The same, run by run [m/s].
    degrees_of_freedom : int
        Fitted samples minus free parameters.
    initial_speeds : tuple of float
        Each run's initial speed [m/s] (its first sample, given, or fitted).
    success : bool
        True if the optimiser converged, the Jacobian has full rank and the data
        determine the ship: the fitted mass, and the resistance at the 10th, 50th and
        90th percentiles of the recorded speeds under way (above a tenth of the
        largest), each have a standard error of at most
        :data:`MAX_RELATIVE_ERROR` (50 %) of their value, a power law's exponent is
        not on a bound (0.5 or 6), and the RMS residual is at most
        :data:`MAX_NOISE_RATIO` (5) times :attr:`noise`. :attr:`message` names what
        fails.
    message : str
        The optimiser's message, and a note on any parameter not identified; when the
        noise was given, how it compares with what the samples show.
    noise : float
        The speed noise [m/s] the misfit test used: the one given (``noise=``), or
        the samples' own (:func:`sample_noise`, at least :data:`NOISE_FLOOR` of the
        top speed).
    noise_given : bool
        Whether :attr:`noise` was given rather than estimated.
    misfit : bool
        Whether the RMS residual is more than :data:`MAX_NOISE_RATIO` times
        :attr:`noise` (then not a success).
    noise_correlation : float
        The residuals' lag-1 autocorrelation [-], pooled over the runs: about 0 for
        white noise, near 1 for waves or a filtered log.
    effective_samples : float
        The fitted samples' worth in independent ones [-], ``N_eff = N / k``, with
        ``k >= 1`` the residuals' long-run variance over their variance: the larger of
        an autoregressive model's and the AR(1) one of their lag-1 autocorrelation. The
        covariance is ``k`` times the independent-noise one (docs/fit.md, "Correlated
        noise").
    noise_order : int
        The order of that autoregressive model [-] (0: none found beside white noise;
        ``k`` may still come from the lag-1 estimate).
    nfev : int
        Simulations of all runs the optimiser needed.
    runs : tuple of TrialRun
        The runs fitted, in SI units.
    propeller : Propeller or None
    """

    curve: ResistanceCurve
    mass: float
    law: str
    parameters: dict
    standard_errors: dict
    confidence_intervals: dict
    confidence: float
    covariance: np.ndarray
    parameter_names: tuple[str, ...]
    residual: float
    run_residuals: tuple[float, ...]
    degrees_of_freedom: int
    initial_speeds: tuple[float, ...]
    success: bool
    message: str
    nfev: int
    runs: tuple[TrialRun, ...] = field(repr=False)
    propeller: Propeller | None = field(default=None, repr=False)
    noise: float = math.nan
    noise_given: bool = False
    misfit: bool = False
    noise_correlation: float = 0.0
    effective_samples: float = math.nan
    noise_order: int = 0

    @property
    def speed_span(self) -> tuple[float, float]:
        """The lowest and highest recorded speeds [m/s] over the runs: where the data
        determine the curve. Outside it the fitted curve is extrapolated, and a model
        built on it bounds the extrapolation, not the ship."""
        speeds = np.concatenate([r.speed for r in self.runs])
        return float(np.min(speeds)), float(np.max(speeds))

    def uncertainty(self, speeds=None, confidence=None):
        """The fit's confidence region as an :class:`~fuzzyship.uncertainty.Uncertainty`
        (``resistance_factor`` and, when the mass was fitted, ``mass``), for a model on
        :attr:`curve` and :attr:`mass`: its bounds then hold every ship the region
        allows, not the fitted one alone (docs/fit.md, "From a fit to bounds on the
        ship").

        The region is the linearised one of :attr:`covariance` (correlated noise taken
        in), projected by Scheffé's method: ``q = sqrt(p F_{p, dof}(confidence))`` for
        the ``p`` curve parameters and the mass, so that the curve at every speed and
        the mass hold at once. A power law's ``ln R(u)`` is linear in ``ln c`` and the
        exponent, so the factor is ``exp(±q se(ln R(u)))``; a polynomial's ``R(u)`` is
        linear in its coefficients, and the factor is ``1 ± q se(R(u))/R(u)``; each at
        its widest over ``speeds``.

        Parameters
        ----------
        speeds : array_like, optional
            Speeds [m/s], > 0, where the factor must hold (default: 201 across
            :attr:`speed_span`, from at least a tenth of its top, where a power law's
            ``se(ln R)`` would grow without end as ``u -> 0``). Below and above them
            the factor is extrapolated like the curve.
        confidence : float, optional
            Level [-] of the region, in (0, 1) (default: :attr:`confidence`).

        Returns
        -------
        Uncertainty

        Raises
        ------
        ParameterError
            For a fit that did not succeed, bad speeds or level, or a region that
            allows a resistance or mass of zero (the data do not determine the ship).
        """
        from .uncertainty import Uncertainty

        if not self.success:
            raise ParameterError(f"the fit did not succeed ({self.message}), so its "
                                 "intervals bound nothing")
        level = self.confidence if confidence is None else confidence
        if isinstance(level, bool) or not isinstance(level, (int, float)) or not (
                0.0 < level < 1.0):
            raise ParameterError(f"confidence must be a number in (0, 1), such as 0.95, "
                                 f"got {level!r}")
        low, high = self.speed_span
        if speeds is None:
            start = max(low, 0.1 * high)
            speeds = np.linspace(start, high, 201) if high > 0 else np.zeros(0)
        u = np.atleast_1d(check_real("speeds", speeds)).astype(float).ravel()
        if not u.size or not np.all(np.isfinite(u) & (u > 0)):
            raise ParameterError(f"speeds must be finite speeds > 0 [m/s], got "
                                 f"{speeds!r}")
        names = self.parameter_names
        power = isinstance(self.curve, PowerLaw)
        free = [n for n in names if n in ("coefficient", "exponent")
                or (n[:1] == "c" and n[1:].isdigit())]
        joint = len(free) + ("mass" in names)
        q = math.sqrt(joint * float(stats.f.ppf(level, joint, max(self.degrees_of_freedom, 1))))
        cov = np.asarray(self.covariance)
        at = [names.index(n) for n in free]
        block = cov[np.ix_(at, at)]
        # each parameter's sensitivity of ln R(u) (power law) or R(u)/R(u) (polynomial)
        rows = []
        for n in free:
            if n == "coefficient":
                rows.append(np.full(u.size, 1.0 / self.parameters["coefficient"]))
            elif n == "exponent":
                rows.append(np.log(u))
            else:
                rows.append(u ** int(n[1:]) / np.asarray(self.curve(u), dtype=float))
        g = np.array(rows)
        relative = float(np.sqrt(np.max(np.einsum("iu,ij,ju->u", g, block, g)))) * q
        if not math.isfinite(relative):
            raise ParameterError("the fit's covariance is not finite: the data do not "
                                 "determine the curve")
        if power:
            factor = (math.exp(-relative), math.exp(relative))
        elif relative < 1.0:
            factor = (1.0 - relative, 1.0 + relative)
        else:
            raise ParameterError(
                f"the fit's region allows a resistance of zero at some of the speeds (a "
                f"relative error of {relative / q:.3g}, times {q:.3g} at this level): the "
                "data do not determine the curve there")
        mass = None
        if "mass" in names:
            se = math.sqrt(max(float(cov[names.index("mass"), names.index("mass")]), 0.0))
            mass = (self.mass - q * se, self.mass + q * se)
            if not mass[0] > 0.0:
                raise ParameterError(f"the fit's region allows a mass of {mass[0]:.4g} kg, "
                                     "not > 0: the data do not determine the mass")
        return Uncertainty(resistance_factor=factor, mass=mass)

    def simulate(self, times=None) -> tuple[np.ndarray, ...]:
        """The fitted model's speed [m/s] on every run, for plotting against the data.

        Parameters
        ----------
        times : sequence of array_like, optional
            Output times [s] per run, each inside its run's time span; the sample
            times by default.

        Returns
        -------
        tuple of numpy.ndarray
            One speed array per run, in the order of :attr:`runs`.
        """
        if times is None:
            times = [None] * len(self.runs)
        elif len(times) != len(self.runs):
            raise ParameterError(
                f"times must hold one array per run ({len(self.runs)}), got {len(times)}"
            )
        return tuple(
            simulate_run(run, self.curve, self.mass, u0=u0, propeller=self.propeller, times=tt)
            for run, u0, tt in zip(self.runs, self.initial_speeds, times, strict=True)
        )

    def residuals(self) -> tuple[np.ndarray, ...]:
        """Measured minus simulated speed [m/s] at every sample, one array per run."""
        return tuple(run.speed - sim for run, sim in zip(self.runs, self.simulate(), strict=True))


# -- argument handling ------------------------------------------------------------


def _is_number(value) -> bool:
    """True for one real number (not a sequence, not text)."""
    return isinstance(value, (int, float, np.number)) or (
        isinstance(value, np.ndarray) and value.ndim == 0)


def _is_several(value) -> bool:
    """True if ``value`` holds several runs (a sequence of arrays or a 2-D array)."""
    if isinstance(value, np.ndarray):
        return value.ndim == 2
    if isinstance(value, (list, tuple)) and len(value) > 0:
        return all(not _is_number(v) and not isinstance(v, (str, bytes)) for v in value)
    return False


def _per_run(name: str, value, count: int, several: bool) -> list:
    """One entry of ``value`` per run; a single number serves every run."""
    if value is None:
        return [None] * count
    if not several:
        return [value]
    if _is_number(value):
        return [value] * count
    if not isinstance(value, (list, tuple, np.ndarray)) or len(value) != count:
        got = len(value) if isinstance(value, (list, tuple, np.ndarray)) else repr(value)
        raise ParameterError(
            f"{name} must hold one array (or number) per run: t has {count} runs, {name} "
            f"has {got}"
        )
    return list(value)


def _runs_from_arguments(t, u, thrust, shaft_speed, rpm) -> list[TrialRun]:
    records = [t] if isinstance(t, TrialRun) else (
        list(t) if isinstance(t, (list, tuple)) and t and all(isinstance(r, TrialRun) for r in t)
        else None)
    if records is not None:
        extra = [k for k, v in (("u", u), ("thrust", thrust), ("shaft_speed", shaft_speed),
                                ("rpm", rpm)) if v is not None]
        if extra:
            raise ParameterError(
                f"{join(extra)} must not be given with TrialRun records, which carry their "
                "own speed, thrust or shaft speed"
            )
        return records
    if u is None:
        raise ParameterError("u [m/s] is required: the measured speeds at times t")
    if shaft_speed is not None and rpm is not None:
        raise ParameterError("give shaft_speed [rev/s] or the deprecated rpm [rev/min], not "
                             "both")
    if rpm is not None:
        warn_deprecated(RPM_DEPRECATED)
    speed_name, n_given = ("rpm", rpm) if rpm is not None else ("shaft_speed", shaft_speed)
    if thrust is not None and n_given is not None:
        raise ParameterError(
            f"give exactly one of thrust [N] and {speed_name}, got both: with a shaft speed "
            "the thrust is the propeller's at the simulated speed"
        )
    if thrust is None and n_given is None:
        raise ParameterError(
            "give exactly one of thrust [N] and shaft_speed [rev/s] (with propeller), got none"
        )
    several = _is_several(t)
    ts = list(t) if several else [t]
    count = len(ts)
    if several and not _is_several(u):
        raise ParameterError(f"t holds {count} runs, so u must hold one speed array per run, "
                             f"got {u!r}")
    us = _per_run("u", u, count, several)
    inputs = _per_run("thrust" if thrust is not None else speed_name,
                      thrust if thrust is not None else n_given, count, several)
    runs = []
    for i, (ti, ui, xi) in enumerate(zip(ts, us, inputs, strict=True)):
        sfx = f"[{i}]" if several else ""
        tt = _finite_series(f"t{sfx}", ti)
        if tt.size < MIN_RUN_SAMPLES:
            raise ParameterError(f"t{sfx} has {tt.size} samples; a run needs at least "
                                 f"{MIN_RUN_SAMPLES}")
        steps = np.diff(tt)
        if np.any(steps <= 0):
            k = int(np.argmax(steps <= 0)) + 1
            raise ParameterError(
                f"t{sfx} must be strictly increasing, but t{sfx}[{k}] = {float(tt[k])!r} s "
                f"follows t{sfx}[{k - 1}] = {float(tt[k - 1])!r} s"
            )
        uu = _samples(f"u{sfx}", ui, tt.size, f"t{sfx}")
        if thrust is not None:
            runs.append(TrialRun(tt, uu, thrust=_samples(f"thrust{sfx}", xi, tt.size, f"t{sfx}"),
                                 name=f"run {i}" if several else None))
            continue
        n = _samples(f"{speed_name}{sfx}", xi, tt.size, f"t{sfx}")
        if rpm is not None:
            n = rpm_to_rev_per_s(n)
        runs.append(TrialRun(tt, uu, shaft_speed=n, name=f"run {i}" if several else None))
    return runs


def _check_law(law, degree) -> tuple[str, int | None]:
    if not isinstance(law, str) or law not in LAWS:
        raise ParameterError(f"unknown law {law!r}{did_you_mean(law, LAWS)}; allowed: "
                             f"{join(LAWS)}")
    if law != "polynomial":
        if degree is not None:
            raise ParameterError(f"degree is only for law='polynomial', got degree={degree!r} "
                                 f"with law={law!r}")
        return law, None
    if isinstance(degree, bool) or not isinstance(degree, (int, np.integer)) or degree < 1:
        raise ParameterError(
            f"law='polynomial' needs degree, an integer >= 1 (3 for linear, quadratic and "
            f"cubic damping), got degree={degree!r}"
        )
    return law, int(degree)


def _check_u0(u0, count: int):
    """``None`` (first samples), ``'fit'``, or a tuple of given initial speeds [m/s]."""
    if u0 is None or (isinstance(u0, str) and u0 == "fit"):
        return u0
    if isinstance(u0, str):
        raise ParameterError(f"u0 must be None (first samples), 'fit' or speeds [m/s], got "
                             f"{u0!r}")
    values = _finite_series("u0", [u0] if _is_number(u0) else u0)
    if values.size == 1:
        values = np.full(count, values[0])
    if values.size != count:
        raise ParameterError(f"u0 must hold one initial speed per run ({count}), got "
                             f"{values.size}")
    return tuple(float(v) for v in values)


# -- the least-squares problem ----------------------------------------------------


class _Problem:
    """Output-error residuals and their exact Jacobian by forward sensitivities.

    Internal parameters (see docs/fit.md, "Parameterisation"):

    * power: ``x0 = ln R_ref`` with ``R_ref = c u_ref^l``, ``x1 = l``;
    * quadratic: ``x0 = ln R_ref``;
    * polynomial: ``x_k = c_k u_ref^k / F_ref`` (>= 0);
    * ``ln(m / m_start)`` when the mass is free; ``u0`` [m/s] per run when fitted.
    """

    def __init__(self, runs, law, degree, mass, u0, propeller, start):
        self.runs, self.law, self.degree = runs, law, degree
        self.propeller = propeller
        self.params = None if propeller is None else np.asarray(propeller.kernel_params)
        self.u_ref = start["u_ref"]
        self.f_ref = start["f_ref"]
        self.m_start = start["mass"]
        self.mass_fixed = mass
        self.n_curve = {"power": 2, "quadratic": 1}.get(law, degree)
        self.i_mass = None if mass is not None else self.n_curve
        base = self.n_curve + (mass is None)
        self.fit_u0 = u0 == "fit"
        self.i_u0 = [base + i for i in range(len(runs))] if self.fit_u0 else None
        self.n_par = base + (len(runs) if self.fit_u0 else 0)
        self.u0_fixed = (None if self.fit_u0 else
                         tuple(float(r.speed[0]) for r in runs) if u0 is None else u0)
        # residuals: with u0 the first sample, that sample's residual is 0 by construction
        self.first = [1 if u0 is None else 0 for _ in runs]
        # each run's fitted samples, in the residuals' order
        self.run_sizes = [r.time.size - k for r, k in zip(runs, self.first, strict=True)]
        self.n_res = sum(self.run_sizes)
        self._cache = (None, None, None)
        self.stiff_points = 0  # trial points whose ODE was too stiff to follow

    # -- parameter maps

    def curve_terms(self, x, u):
        """``R(u)`` [N], ``dR/du`` [N s/m] and ``dR/dx_curve`` for one speed."""
        a = abs(u) / self.u_ref
        s = 1.0 if u > 0 else -1.0 if u < 0 else 0.0
        if self.law in ("power", "quadratic"):
            r_ref = math.exp(x[0])
            ell = x[1] if self.law == "power" else 2.0
            if a == 0.0:
                return 0.0, (r_ref / self.u_ref if ell == 1.0 else 0.0), (0.0, 0.0)[:self.n_curve]
            an = a**ell
            r = r_ref * s * an
            dr_du = ell * r_ref * an / (a * self.u_ref)
            grads = (r, r * math.log(a)) if self.law == "power" else (r,)
            return r, dr_du, grads
        grads, r, dr_du, ak = [], 0.0, 0.0, 1.0
        for k in range(1, self.degree + 1):
            dr_du += k * x[k - 1] * ak * self.f_ref / self.u_ref
            ak *= a
            grads.append(self.f_ref * s * ak)
            r += x[k - 1] * grads[-1]
        return r, dr_du, grads

    def mass(self, x) -> float:
        return self.mass_fixed if self.i_mass is None else self.m_start * math.exp(x[self.i_mass])

    def curve(self, x) -> ResistanceCurve:
        if self.law == "polynomial":
            return PolynomialResistance(tuple(
                max(float(x[k - 1]), 0.0) * self.f_ref / self.u_ref**k
                for k in range(1, self.degree + 1)))
        ell = float(x[1]) if self.law == "power" else 2.0
        return PowerLaw(math.exp(x[0]) / self.u_ref**ell, ell)

    def natural(self, x):
        """SI parameter values, their names and ``G = d(natural)/d(x)``."""
        names, values = [], []
        g = np.zeros((self.n_par, self.n_par))
        if self.law == "polynomial":
            for k in range(1, self.degree + 1):
                names.append(f"c{k}")
                values.append(x[k - 1] * self.f_ref / self.u_ref**k)
                g[k - 1, k - 1] = self.f_ref / self.u_ref**k
        else:
            ell = float(x[1]) if self.law == "power" else 2.0
            c = math.exp(x[0]) / self.u_ref**ell
            names.append("coefficient")
            values.append(c)
            g[0, 0] = c
            if self.law == "power":
                names.append("exponent")
                values.append(ell)
                g[0, 1] = -c * math.log(self.u_ref)
                g[1, 1] = 1.0
        if self.i_mass is not None:
            names.append("mass")
            values.append(self.mass(x))
            g[self.i_mass, self.i_mass] = values[-1]
        if self.fit_u0:
            for i, j in enumerate(self.i_u0):
                names.append(f"u0[{i}]")
                values.append(float(x[j]))
                g[j, j] = 1.0
        return names, np.array(values, dtype=float), g

    def initial_speeds(self, x):
        if self.fit_u0:
            return tuple(float(x[j]) for j in self.i_u0)
        return self.u0_fixed

    # -- simulation with sensitivities

    def _simulate(self, i, x):
        """Speed and its sensitivities ``du/dx_j`` at the run's sample times."""
        run = self.runs[i]
        tt = run.time
        m = self.mass(x)
        n_curve = self.n_curve
        # state: u, then du/dx for the curve parameters, the mass and this run's u0
        cols = list(range(n_curve))
        if self.i_mass is not None:
            cols.append(self.i_mass)
        if self.fit_u0:
            cols.append(self.i_u0[i])
        k = len(cols)
        y0 = np.zeros(1 + k)
        y0[0] = self.initial_speeds(x)[i]
        if self.fit_u0:
            y0[k] = 1.0
        b = np.zeros(k)
        params = self.params
        forcing = run.shaft_speed if run.uses_propeller else run.thrust
        with_mass = self.i_mass is not None

        calls = [0]
        budget = _FIT_CALLS + _FIT_CALLS_PER_SAMPLE * tt.size
        # a trial point stiff beyond the budget is known before integrating: the
        # explicit method's step is at most about 3.3 time constants m / (dR/du)
        top = float(np.max(np.abs(run.speed)))
        slope = max(abs(self.curve_terms(x, top)[1]), abs(self.curve_terms(x, -top)[1]))
        if slope > 0.0 and 12.0 * (tt[-1] - tt[0]) * slope / (3.3 * m) > budget:
            self.stiff_points += 1
            return None, cols

        def rhs(t, y):
            calls[0] += 1
            if calls[0] > budget:  # a trial point the explicit solver cannot follow
                raise _Stiff
            u = y[0]
            v = _input_at(t, tt, forcing)
            if params is None or not run.uses_propeller:
                thrust, dthrust = v, 0.0
            else:
                h = 1e-6 * (1.0 + abs(u))
                thrust = net_thrust_kernel(params, u, v)
                dthrust = (net_thrust_kernel(params, u + h, v)
                           - net_thrust_kernel(params, u - h, v)) / (2.0 * h)
            r, dr_du, grads = self.curve_terms(x, u)
            f = (thrust - r) / m
            for j in range(n_curve):
                b[j] = -grads[j] / m
            if with_mass:
                b[n_curve] = -f  # d f / d ln m
            out = np.empty_like(y)
            out[0] = f
            out[1:] = ((dthrust - dr_du) / m) * y[1:] + b
            return out

        scale = max(1.0, float(np.max(np.abs(run.speed))))
        atol = np.full(1 + k, 1e-6 * scale)  # sensitivities: rtol only, in effect
        atol[0] = _ATOL * scale
        try:
            sol = integrate.solve_ivp(rhs, (float(tt[0]), float(tt[-1])), y0,
                                      method="DOP853", t_eval=tt, rtol=_RTOL, atol=atol)
        except _Stiff:
            self.stiff_points += 1
            return None, cols
        if not sol.success or sol.y.shape[1] != tt.size:
            return None, cols
        return sol.y, cols

    def evaluate(self, x):
        """Residuals (simulated minus measured [m/s]) and their Jacobian."""
        x = np.asarray(x, dtype=float)
        if self._cache[0] is not None and np.array_equal(self._cache[0], x):
            return self._cache[1], self._cache[2]
        res = np.empty(self.n_res)
        jac = np.zeros((self.n_res, self.n_par))
        row = 0
        for i, run in enumerate(self.runs):
            y, cols = self._simulate(i, x)
            first = self.first[i]
            n = run.time.size - first
            if y is None:  # a trial step the integrator cannot follow: a large residual
                res[row:row + n] = 1e3 * max(1.0, float(np.max(np.abs(run.speed))))
            else:
                res[row:row + n] = y[0, first:] - run.speed[first:]
                jac[row:row + n, cols] = y[1:, first:].T
            row += n
        self._cache = (x.copy(), res, jac)
        return res, jac


# -- starting values --------------------------------------------------------------


def _integral_start(runs, law, degree, mass, propeller):
    """Starting values from the integrated surge equation (equation error).

    Over windows ``[t_a, t_b]`` of each run, ``m (u_b - u_a) + int R(u) dt = int T dt``
    is linear in ``m`` and the curve coefficients for a fixed exponent; trapezoidal
    integrals of the *measured* samples (never a difference quotient) make it
    robust to noise. Non-negative least squares solves it; the power-law exponent is
    scanned. These are starting values only.
    """
    rows_du, rows_t, rows_u = [], [], []
    for run in runs:
        thrust = (propeller.net_thrust(run.speed, run.shaft_speed) if run.uses_propeller
                  else run.thrust)
        n = run.time.size
        w = max(1, n // 20)
        idx = np.unique(np.r_[np.arange(0, n, w), n - 1])
        cum_t = integrate.cumulative_trapezoid(thrust, run.time, initial=0.0)
        rows_du.append(np.diff(run.speed[idx]))
        rows_t.append(np.diff(cum_t[idx]))
        rows_u.append((run, idx))
    du = np.concatenate(rows_du)
    ft = np.concatenate(rows_t)

    def basis(powers):
        cols = []
        for p in powers:
            pieces = []
            for run, idx in rows_u:
                phi = np.sign(run.speed) * np.abs(run.speed) ** p
                cum = integrate.cumulative_trapezoid(phi, run.time, initial=0.0)
                pieces.append(np.diff(cum[idx]))
            cols.append(np.concatenate(pieces))
        return np.column_stack(cols)

    def solve(powers):
        a = basis(powers)
        rhs = ft.copy()
        if mass is None:
            a = np.column_stack([du, a])
        else:
            rhs = rhs - mass * du
        norms = np.linalg.norm(a, axis=0)
        norms[norms == 0] = 1.0
        coef, resid = optimize.nnls(a / norms, rhs)
        return coef / norms, resid

    if law == "polynomial":
        coef, _ = solve(range(1, degree + 1))
        ell = None
    elif law == "quadratic":
        coef, _ = solve([2.0])
        ell = 2.0
    else:
        best = None
        for trial in np.linspace(1.2, 3.6, 25):
            coef_i, resid = solve([trial])
            if best is None or resid < best[0]:
                best = (resid, coef_i, float(trial))
        _, coef, ell = best
    m0 = mass
    if mass is None:
        m0, coef = coef[0], coef[1:]
    return m0, coef, ell


def _starting_point(runs, law, degree, mass, propeller):
    speeds = np.concatenate([r.speed for r in runs])
    u_ref = float(np.sqrt(np.mean(speeds**2)))
    if u_ref == 0.0:
        raise ParameterError("every speed sample is 0 m/s; the trial shows no motion to fit")
    m0, coef, ell = _integral_start(runs, law, degree, mass, propeller)
    if mass is None:
        # A run without a visible transient (a steady run, a tiny window) gives no or a
        # tiny mass. Start instead where the time constant m/R' is the longest run's
        # length: a mass of 1 kg made a ship's ODE so stiff that the fit's explicit
        # integrator all but stopped. The fit then says the mass is not identified.
        duration = max(r.time[-1] - r.time[0] for r in runs)
        if law == "polynomial":
            slope = float(sum(k * c * u_ref ** (k - 1) for k, c in enumerate(coef, 1)))
        else:
            slope = float(coef[0]) * ell * u_ref ** (ell - 1.0)
        floor = 1e-3 * slope * duration  # time constants shorter than this are unseen
        if not m0 > floor:
            m0 = slope * duration if slope > 0 else 1.0
    if law == "polynomial":
        terms = np.array([c * u_ref**k for k, c in enumerate(coef, 1)])
        f_ref = float(terms.sum()) if terms.sum() > 0 else 1.0
        x_curve = list(terms / f_ref) if terms.sum() > 0 else [1.0 / degree] * degree
    else:
        r_ref = float(coef[0]) * u_ref**ell
        if not r_ref > 0:
            r_ref = (mass if mass is not None else m0) * u_ref / max(
                r.time[-1] - r.time[0] for r in runs)
        f_ref = r_ref
        x_curve = [math.log(r_ref)] + ([ell] if law == "power" else [])
    start = {"u_ref": u_ref, "f_ref": f_ref, "mass": float(m0)}
    return start, x_curve


# -- the fit ----------------------------------------------------------------------


def fit_trial(t, u=None, *, thrust=None, shaft_speed=None, rpm=None,
              propeller: Propeller | None = None, law: str = "power", degree: int | None = None,
              mass: float | None = None, u0="fit", confidence: float = 0.95,
              noise: float | None = None,
              callback: Callable[[], object] | None = None) -> TrialFit:
    """Fit a resistance curve (and the mass) to speed-trial runs by output error.

    The candidate model ``m du/dt = T(t, u) - R(u)`` is simulated on every run from
    its initial speed, and its parameters are those that minimise the sum of squared
    differences between simulated and measured speed over all samples
    (:func:`scipy.optimize.least_squares`, with the exact Jacobian from forward
    sensitivities).

    Parameters
    ----------
    t : array_like, sequence of array_like, TrialRun or sequence of TrialRun
        Sample times [s] of one run (1-D, strictly increasing), or one such array per
        run for several runs. Or :class:`TrialRun` records (from
        :func:`fuzzyship.records.read_trials`, say), which carry their own speed and
        input; then ``u``, ``thrust``, ``shaft_speed`` and ``rpm`` must not be given.
    u : array_like or sequence of array_like
        Measured surge speed [m/s] at ``t``, run by run like ``t``.
    thrust : array_like, float or sequence, optional
        Net thrust on the hull [N] at ``t``; a number is held constant (0 for a
        coast-down). Several runs: one array or number per run, or one number for all.
    shaft_speed : array_like, float or sequence, optional
        Shaft speed [rev/s] at ``t``, like ``thrust``; needs ``propeller``. The thrust
        is then ``propeller.net_thrust(u, n(t))`` at the *simulated* speed.
    rpm : array_like, float or sequence, optional
        Deprecated: the shaft speed [rev/min]; pass ``shaft_speed=rpm/60`` instead
        (:func:`~fuzzyship.propulsion.rpm_to_rev_per_s`). It still works, with a
        :class:`~fuzzyship.errors.DeprecatedSpellingWarning`. Give exactly one of
        ``thrust``, ``shaft_speed`` and ``rpm``.
    propeller : Propeller, optional
        The propeller, required with ``shaft_speed`` or ``rpm``.
    law : {'power', 'quadratic', 'polynomial'}
        ``'power'``: ``R = c u|u|^(l-1)``, fitting ``c`` [N (s/m)^l] and ``l`` [-];
        ``'quadratic'``: ``R = c u|u|``; ``'polynomial'``: ``R = sum_k c_k u|u|^(k-1)``,
        ``k = 1..degree``, each ``c_k >= 0`` [N (s/m)^k].
    degree : int, optional
        Degree of the polynomial (law ``'polynomial'`` only), >= 1.
    mass : float, optional
        Total mass [kg], added mass included. Fitted when not given; that needs a
        run with non-zero thrust (a coast-down alone fixes only ``R/m``).
    u0 : 'fit', None, float or sequence of float
        Initial speeds [m/s]: ``'fit'`` (the default) fits one per run; ``None`` takes
        each run's first sample (whose residual is then 0 and is not counted); numbers
        fix them. The first sample's noise is not in the model, so with ``None`` the
        intervals come out too narrow (docs/fit.md): it is there for a clean record.
    confidence : float
        Level [-] of the confidence intervals, in (0, 1); 0.95 by default.
    noise : float, optional
        The speed log's noise [m/s], its standard deviation about the true speed, if
        known (the log's specification, or the scatter of a run at steady speed). A
        fit whose RMS residual exceeds :data:`MAX_NOISE_RATIO` times the noise is not a
        success. By default the noise is estimated from the samples' second
        differences (:func:`sample_noise`), which do not see correlated noise (waves,
        a filtered log): such data fail the test unless their noise is given here.
    callback : callable, optional
        Called without arguments after each iteration of the least-squares solver (at
        most 200), e.g. to move a progress bar.

    Returns
    -------
    TrialFit
        The fitted curve and mass, parameters with standard errors and linearised
        confidence intervals, residuals, and :meth:`TrialFit.simulate`.

    Raises
    ------
    ParameterError
        Non-increasing or non-finite times, mismatched lengths, non-finite samples,
        fewer fitted samples than parameters + :data:`MIN_EXTRA_SAMPLES`, both or none
        of thrust and shaft speed, shaft speed without a propeller or beyond its
        ``max_shaft_speed``, an unknown law, a mass to fit without any thrust.

    Notes
    -----
    The input is joined linearly between samples (a first-order hold): a recorded
    thrust or shaft speed is a sampled continuous signal, and a linear join keeps the
    right-hand side continuous, which an adaptive integrator needs for its accuracy.
    The covariance is ``k s^2 (J^T J)^-1`` with ``s^2 = SSR / (N - p)``, mapped to the
    SI parameters by the chain rule; the intervals are ``value ± t_{N-p} se``, the
    linearised asymptotic intervals of non-linear least squares (docs/fit.md). ``k >=
    1`` is the residuals' long-run variance over their variance (the larger of an
    autoregressive model's, by Burg's method with its order by AIC, and the AR(1) one
    of their Kendall-corrected lag-1 autocorrelation): with waves or a filtered log the
    samples are not independent, and the intervals of independent noise missed the
    truth in 13 to 17 of 20 fits (docs/fit.md).

    Examples
    --------
    >>> import fuzzyship as fs
    >>> from fuzzyship.fit import fit_trial
    >>> ship = fs.load_model("configs/container_ship.yaml")           # doctest: +SKIP
    >>> fit = fit_trial(t, u, shaft_speed=n, propeller=ship.propeller)  # doctest: +SKIP
    >>> fit.parameters["exponent"], fit.confidence_intervals["mass"]  # doctest: +SKIP
    """
    runs = _runs_from_arguments(t, u, thrust, shaft_speed, rpm)
    law, degree = _check_law(law, degree)
    if mass is not None:
        mass = check_positive("mass", mass)
    if isinstance(confidence, bool) or not isinstance(confidence, (int, float)) or not (
            0.0 < confidence < 1.0):
        raise ParameterError(f"confidence must be a number in (0, 1), such as 0.95, got "
                             f"{confidence!r}")
    u0 = _check_u0(u0, len(runs))
    if noise is not None:
        noise = check_positive("noise", noise)
        recorded = np.concatenate([r.speed for r in runs])
        span = float(np.max(recorded) - np.min(recorded))
        if not noise < 0.5 * span:
            # noise as large as the speeds' own changes would accept any model at all
            raise ParameterError(
                f"noise = {noise!r} m/s is not below half the span of the recorded speeds "
                f"({span:.6g} m/s): a log that noisy determines nothing; give the speed "
                "log's noise, its standard deviation [m/s] (in the CLI, in the config's "
                "speed unit)")
    if any(r.uses_propeller for r in runs):
        if propeller is None:
            raise ParameterError(
                "a shaft speed (shaft_speed) needs propeller=Propeller(...) to turn it "
                "into thrust; give the propeller, or thrust [N] instead"
            )
        _check_fit_propeller(propeller, "")
        nmax = propeller.max_shaft_speed
        for i, r in enumerate(runs):
            if r.uses_propeller:
                k = int(np.argmax(np.abs(r.shaft_speed)))
                within_max_shaft_speed(
                    r.shaft_speed, nmax, f"run {i} ({r.name or 'unnamed'}): shaft speed [{k}] =",
                    ParameterError)
    if mass is None and not any(
            np.any(r.shaft_speed != 0) if r.uses_propeller else np.any(r.thrust != 0)
            for r in runs):
        raise ParameterError(
            "mass cannot be fitted from runs without thrust: with T = 0 the data fix only "
            "R(u)/m. Give mass=... [kg], or add a run with non-zero thrust or shaft speed"
        )

    n_curve = {"power": 2, "quadratic": 1}.get(law, degree)
    n_par = n_curve + (mass is None) + (len(runs) if u0 == "fit" else 0)
    n_fitted = sum(r.time.size - (1 if u0 is None else 0) for r in runs)
    if n_fitted < n_par + MIN_EXTRA_SAMPLES:
        raise ParameterError(
            f"too few samples to fit: {n_fitted} fitted speed sample(s) for {n_par} free "
            f"parameter(s); need at least {n_par + MIN_EXTRA_SAMPLES} (parameters + "
            f"{MIN_EXTRA_SAMPLES})" + (" (each run's first sample is its initial speed)"
                                       if u0 is None else "")
        )

    start, x_curve = _starting_point(runs, law, degree, mass, propeller)
    problem = _Problem(runs, law, degree, mass, u0, propeller, start)
    x0 = list(x_curve)
    lower = [-np.inf] * n_curve if law != "polynomial" else [0.0] * n_curve
    upper = [np.inf] * n_curve
    if law == "power":
        x0[1] = float(np.clip(x0[1], *_EXPONENT_BOUNDS))
        lower[1], upper[1] = _EXPONENT_BOUNDS
    if mass is None:
        x0.append(0.0)
        lower.append(-math.log(_MASS_FACTOR))
        upper.append(math.log(_MASS_FACTOR))
    if u0 == "fit":
        x0 += [float(r.speed[0]) for r in runs]
        lower += [-np.inf] * len(runs)
        upper += [np.inf] * len(runs)

    extra = {}
    if callback is not None:
        if not callable(callback):
            raise ParameterError(f"callback must be callable or None, got {callback!r}")
        if "callback" in inspect.signature(optimize.least_squares).parameters:  # scipy 1.16+
            extra["callback"] = lambda *args, **kwargs: callback()
    sol = optimize.least_squares(
        lambda x: problem.evaluate(x)[0], np.array(x0, dtype=float),
        jac=lambda x: problem.evaluate(x)[1], bounds=(lower, upper), method="trf",
        x_scale="jac", ftol=1e-12, xtol=1e-12, gtol=1e-12, max_nfev=MAX_NFEV, **extra,
    )
    return _result(problem, sol, law, confidence, noise, (lower, upper))


#: Largest standard error [-, relative to the value] of the mass, and of the fitted
#: resistance at the recorded speeds, for a fit to count as a success: beyond it the
#: data do not determine the ship (random speeds gave 114 % on the mass).
MAX_RELATIVE_ERROR = 0.5


#: Largest RMS residual [-, times the noise the samples show] for a fit to count as a
#: success: a model that cannot follow the data (a mass given 0.7-2 times the true one)
#: left 10-16 times the noise on the boat's trials and 50 on the container ship's, with
#: an exponent inside its bounds.
MAX_NOISE_RATIO = 5.0

#: The smallest noise [-, relative to the largest recorded speed] the ratio is taken
#: against: noise-free samples that settle show only rounding in their second
#: differences (1e-13 m/s), below the fit's own integration error.
NOISE_FLOOR = 1e-6

#: The highest order [samples] of the autoregressive model of the residuals (their
#: long-run variance, for correlated noise), beside a quarter of the longest run.
MAX_NOISE_ORDER = 40

#: The largest lag-1 autocorrelation [-] the AR(1) inflation takes as it is: 0.999
#: already counts 2,000 samples as one.
MAX_CORRELATION = 0.999

#: The ratio [-] of a run's largest sampling interval to its smallest beyond which the
#: message on correlated noise says that it counts the correlation per sample.
UNEVEN_SAMPLING = 1.5

#: The variance inflation ``k`` [-] from which :attr:`TrialFit.message` notes the
#: residuals' correlation (2: standard errors 1.4 times wider).
CORRELATION_NOTE = 2.0


def parameter_in_units(fit, name: str, speed: float = 1.0, force: float = 1.0,
                       mass: float = 1.0) -> tuple[float, float]:
    """A fitted parameter and its standard error in other units.

    Parameters
    ----------
    fit : TrialFit
    name : str
        One of ``fit.parameter_names``.
    speed, force, mass : float
        The units' sizes [m/s, N, kg per unit], e.g. a knot's 0.514444 m/s.

    Returns
    -------
    (value, standard error) : tuple of float
        In those units. A power law's coefficient has the unit ``force/speed^l`` of the
        fitted exponent, so its error carries the exponent's share, by the covariance.
    """
    value, se = fit.parameters[name], fit.standard_errors[name]
    if name == "mass":
        scale = 1.0 / mass
    elif name.startswith("u0["):
        scale = 1.0 / speed
    elif name == "exponent":
        scale = 1.0
    elif name == "coefficient":
        scale = speed ** fit.parameters.get("exponent", 2.0) / force
        if "exponent" in fit.parameters and math.isfinite(se) and speed != 1.0:
            names = fit.parameter_names
            i, j = names.index("coefficient"), names.index("exponent")
            cov = np.asarray(fit.covariance)
            g = np.array([scale, value * scale * math.log(speed)])  # d c_file / d (c, l)
            block = np.array([[cov[i, i], cov[i, j]], [cov[j, i], cov[j, j]]])
            return value * scale, float(np.sqrt(max(float(g @ block @ g), 0.0)))
    else:  # c_k of a polynomial
        scale = speed ** int(name[1:]) / force
    return value * scale, se * abs(scale)


def sample_noise(runs) -> float:
    """The speed noise [m/s] the samples themselves show: from each run's second
    differences, whose scatter a smooth speed barely adds to (``sd(d2) = sqrt(6) sigma``
    for white noise; a median absolute deviation, so that a step or a spike does not
    count). The largest over the runs; 0 for noise-free samples."""
    noise = 0.0
    for r in runs:
        d2 = np.diff(np.asarray(r.speed, dtype=float), 2)
        if d2.size >= 3:
            mad = float(np.median(np.abs(d2 - np.median(d2))))
            noise = max(noise, 1.4826 * mad / math.sqrt(6.0))
    return noise


def _poorly_determined(problem: _Problem, x, cov_x) -> list[str]:
    """What the data leave undetermined: the fitted mass, or the resistance at the 10th,
    50th or 90th percentile of the recorded speeds under way (above a tenth of the
    largest), with a standard error above :data:`MAX_RELATIVE_ERROR` of its value (from
    the internal covariance ``cov_x``)."""
    loose = []
    if problem.i_mass is not None:  # x holds ln(m / m_start): its error is relative
        rel = math.sqrt(max(cov_x[problem.i_mass, problem.i_mass], 0.0))
        if rel > MAX_RELATIVE_ERROR:
            loose.append(f"the mass ({rel:.0%})")
    speeds = np.abs(np.concatenate([r.speed for r in problem.runs]))
    # under way: samples at rest (a log started before the engine) are noise about 0,
    # where R is a fraction of a newton that no data determine and no one needs
    speeds = speeds[speeds > 0.1 * float(np.max(speeds, initial=0.0))]
    nc = problem.n_curve
    for u in (np.unique(np.percentile(speeds, [10.0, 50.0, 90.0])) if speeds.size else []):
        r, _, grads = problem.curve_terms(x, float(u))
        g = np.asarray(grads, dtype=float)
        se = math.sqrt(max(float(g @ cov_x[:nc, :nc] @ g), 0.0))
        if abs(r) > 0.0 and se > MAX_RELATIVE_ERROR * abs(r):
            loose.append(f"R({float(u):.3g} m/s) ({se / abs(r):.0%})")
    return loose


def _result(problem: _Problem, sol, law: str, confidence: float,
            given_noise: float | None, bounds) -> TrialFit:
    x = sol.x
    res, jac = problem.evaluate(x)
    n_res, n_par = jac.shape
    dof = n_res - n_par
    ssr = float(res @ res)
    s2 = ssr / dof
    # covariance of the internal parameters by SVD, so a rank-deficient J is reported
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    # the sensitivities are integrated to rtol only, so a direction 10 rtol weaker than
    # the strongest is indistinguishable from an unidentified one
    tol = sv[0] * 10.0 * _RTOL if sv.size else 0.0
    full_rank = bool(sv.size == n_par and np.all(sv > tol))
    names, values, g = problem.natural(x)
    # correlated noise (waves, a filtered log) carries fewer independent samples than
    # it has: the covariance is scaled by its long-run variance inflation (docs/fit.md)
    inflation, noise_order, correlation = _noise_inflation(res, problem.run_sizes)
    effective = n_res / inflation
    if full_rank:
        independent = s2 * (vt.T / sv**2) @ vt
        cov_x = inflation * independent
        cov = g @ cov_x @ g.T
        se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    else:
        cov = np.full((n_par, n_par), np.inf)
        se = np.full(n_par, np.inf)
        weak = vt[-1]
        # name the parameters that move together in the unidentified direction
        unidentified = [names[j] for j in np.flatnonzero(np.abs(weak) > 0.1)]
    cov.flags.writeable = False
    q = float(stats.t.ppf(0.5 + confidence / 2.0, dof))
    message = str(sol.message).rstrip(".")
    if inflation >= CORRELATION_NOTE:
        message += (f"; the residuals are correlated (lag-1 autocorrelation {correlation:.3g}), "
                    f"so the {n_res} samples count as {effective:.3g} independent ones: the "
                    f"standard errors are widened {math.sqrt(inflation):.3g} times (correlated "
                    "noise, or a model that does not follow the data)")
        uneven = _uneven_sampling(problem.runs)
        if uneven:
            message += (f" - counted per sample, while the sampling interval of {uneven} "
                        "varies by more than half, so read the widening with care "
                        "(docs/fit.md)")
    if not full_rank:
        message += (f"; the Jacobian is rank-deficient: the data do not identify "
                    f"{join(unidentified)} (standard errors are inf)")
    # trf ends strictly inside its bounds, and whether it flags the bound as active
    # varies between scipy versions (1.17 left an exponent at 0.5 + 2e-11 unflagged)
    on_bound = sol.active_mask != 0
    for bound in (np.asarray(b, dtype=float) for b in bounds):
        finite = np.isfinite(bound)
        on_bound[finite] |= (np.abs(x[finite] - bound[finite])
                             <= 1e-8 * np.maximum(1.0, np.abs(bound[finite])))
    active = [names[j] for j in np.flatnonzero(on_bound)]
    if active:
        message += (f"; {join(active)} ended on a bound, where the linearised interval "
                    "does not hold")
    # a coefficient at 0 is a term the data do not need; an exponent at its bound is
    # a law that cannot follow the data (a mass 7.5 times too light ended at 6)
    exponent_bound = law == "power" and "exponent" in active
    if exponent_bound:
        message += (" (no hull's exponent is 0.5 or 6: the power law cannot follow these "
                    "data; check their units and the mass, or fit law='polynomial')")
    if problem.stiff_points:
        message += (f"; {problem.stiff_points} trial point(s) made a run's ODE too stiff to "
                    "follow and counted as misfits (check the mass's units, or the data)")
    # what the data determine is judged on the errors of independent noise: the
    # inflation is a cautious estimate (wide for smooth noise) that would refuse fits
    # whose estimates are good (8 s waves: within 2 %, refused at 55 %)
    loose = _poorly_determined(problem, x, independent) if full_rank else []
    if loose:
        message += (f"; the data do not determine {join(loose, 'and', quote=False)} "
                    f"(standard errors above {MAX_RELATIVE_ERROR:.0%} of the value): runs "
                    "that accelerate or decelerate across the speeds of interest, with the "
                    "thrust or shaft speed recorded, pin them down (check the data's "
                    "columns and units)")
    per_run, row = [], 0
    for n in problem.run_sizes:
        chunk = res[row:row + n]
        per_run.append(float(np.sqrt(np.mean(chunk**2))))
        row += n
    # a model that cannot follow the data leaves residuals far above their noise
    top = max(float(np.max(np.abs(r.speed), initial=0.0)) for r in problem.runs)
    shown = max(sample_noise(problem.runs), NOISE_FLOOR * max(1.0, top))
    noise = shown if given_noise is None else given_noise
    rms = math.sqrt(ssr / n_res)
    misfit = rms > MAX_NOISE_RATIO * noise
    if misfit and given_noise is None:
        message += (f"; the RMS residual {rms:.3g} m/s is {rms / noise:.3g} times the noise "
                    f"the samples show ({noise:.2g} m/s, from their second differences; at "
                    f"most {MAX_NOISE_RATIO:g} is accepted): the model does not follow these "
                    "data (check a given mass, the law, the units of the columns, or the "
                    "propeller), or their noise is correlated (waves, a filtered log), which "
                    "second differences do not see: then give the log's noise, its standard "
                    f"deviation about the true speed (the RMS residual, {rms:.2g} m/s, is "
                    "that if the model is right)")
    elif misfit:
        small = (f"; or the noise given is too small: the residual is {rms / shown:.3g} "
                 f"times the noise the samples show ({shown:.2g} m/s)"
                 if rms <= MAX_NOISE_RATIO * shown else "")
        message += (f"; the RMS residual {rms:.3g} m/s is {rms / noise:.3g} times the noise "
                    f"given ({noise:.2g} m/s; at most {MAX_NOISE_RATIO:g} is accepted): the "
                    "model does not follow these data (check "
                    "a given mass, the law, the units of the columns, or the propeller)"
                    + small)
    elif (given_noise is not None and sol.success and full_rank and not loose
          and not exponent_bound):
        # the acceptance rests on the user's word: say against what, beside the samples'
        message += (f"; the RMS residual {rms:.3g} m/s is accepted against the noise given "
                    f"({noise:.2g} m/s), {rms / shown:.3g} times the noise the samples show "
                    f"({shown:.2g} m/s, from their second differences)")
    return TrialFit(
        curve=problem.curve(x),
        mass=float(problem.mass(x)),
        law=law,
        parameters=dict(zip(names, (float(v) for v in values), strict=True)),
        standard_errors=dict(zip(names, (float(v) for v in se), strict=True)),
        confidence_intervals={n: (float(v - q * e), float(v + q * e))
                              for n, v, e in zip(names, values, se, strict=True)},
        confidence=float(confidence),
        covariance=cov,
        parameter_names=tuple(names),
        residual=rms,
        run_residuals=tuple(per_run),
        degrees_of_freedom=int(dof),
        initial_speeds=tuple(float(v) for v in problem.initial_speeds(x)),
        success=(bool(sol.success) and full_rank and not loose and not exponent_bound
                 and not misfit),
        message=message,
        nfev=int(sol.nfev),
        runs=tuple(problem.runs),
        propeller=problem.propeller,
        noise=float(noise),
        noise_given=given_noise is not None,
        misfit=bool(misfit),
        noise_correlation=float(correlation),
        effective_samples=float(effective),
        noise_order=int(noise_order),
    )


def _uneven_sampling(runs) -> str:
    """The runs (named, or by number) whose largest sampling interval exceeds 1.5 times
    their smallest, as a phrase, or ``""``: there a correlation counted per sample is
    not one per second."""
    uneven = []
    for i, r in enumerate(runs):
        steps = np.diff(r.time)
        if steps.size and float(steps.max()) > UNEVEN_SAMPLING * float(steps.min()):
            uneven.append(repr(r.name) if r.name else f"run {i}")
    return join(uneven, "and", quote=False) if uneven else ""


def _noise_inflation(res, sizes) -> tuple[float, int, float]:
    """``(k, order, rho1)`` for the residuals ``res``, each run's samples in time order
    (``sizes`` of them): ``k`` [-], their long-run variance (spectral density at zero
    frequency) over their variance, 1 for white noise; the order of the
    autoregressive model behind one of its two estimates; and the lag-1
    autocorrelation ``rho1`` [-] behind the other (docs/fit.md, "Correlated noise").

    ``k`` is the larger of (a) the long-run variance of an autoregressive model fitted
    to every run at once by Burg's method, its order the one of least AIC up to
    :data:`MAX_NOISE_ORDER` and a quarter of the longest run, and (b) the AR(1)
    inflation ``(1 + rho)/(1 - rho)`` of ``rho1`` with Kendall's bias correction,
    ``rho`` at most :data:`MAX_CORRELATION`; kept within ``[1, N]``."""
    total = sum(sizes)
    if total < 2:
        return 1.0, 0, 0.0
    runs = []
    row = 0
    for n in sizes:
        runs.append(np.array(res[row:row + n], dtype=float))
        row += n
    gamma0 = sum(float(r @ r) for r in runs) / total
    if not gamma0 > 0.0:
        return 1.0, 0, 0.0
    rho1 = sum(float(r[1:] @ r[:-1]) for r in runs) / (gamma0 * total)
    top = min(MAX_NOISE_ORDER, max(sizes) // 4)
    forward = [r.copy() for r in runs]
    backward = [r.copy() for r in runs]
    coefs = np.zeros(0)
    power = gamma0  # the innovations' variance of the order reached
    best = (total * math.log(power), 0, coefs, power)
    for m in range(1, top + 1):
        num = den = 0.0
        for f, b in zip(forward, backward, strict=True):
            num += float(f[m:] @ b[m - 1:-1])
            den += float(f[m:] @ f[m:] + b[m - 1:-1] @ b[m - 1:-1])
        if not den > 0.0:
            break
        reflection = 2.0 * num / den  # |reflection| <= 1 by Cauchy-Schwarz
        if not abs(reflection) < 1.0:
            break
        coefs = np.concatenate([coefs - reflection * coefs[::-1], [reflection]])
        for i, (f, b) in enumerate(zip(forward, backward, strict=True)):
            new_f = f.copy()
            new_f[m:] = f[m:] - reflection * b[m - 1:-1]
            new_b = b.copy()
            new_b[m:] = b[m - 1:-1] - reflection * f[m:]
            forward[i], backward[i] = new_f, new_b
        power *= 1.0 - reflection * reflection
        aic = total * math.log(power) + 2.0 * m
        if aic < best[0]:
            best = (aic, m, coefs.copy(), power)
    _, order, best_coefs, best_power = best
    gain = 1.0 - float(best_coefs.sum())
    k = best_power / (gamma0 * gain * gain) if gain > 0.0 else math.inf
    # a fit's residuals lose part of their slowest noise to its parameters, and the model
    # above then comes out short (37.7 for AR(1) noise at 0.97, whose k is 65.7): the
    # lag-1 estimate, Kendall-corrected (low by about (1 + 3 rho)/n on a run of n)
    rho = min(rho1 + len(sizes) * (1.0 + 3.0 * rho1) / total, MAX_CORRELATION)
    if rho > 0.0:
        k = max(k, (1.0 + rho) / (1.0 - rho))
    return min(max(k, 1.0), float(total)), order, float(rho1)
