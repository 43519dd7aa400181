"""Hull resistance and surge added mass estimated from a ship's main particulars.

* :class:`HoltropMennen`, the Holtrop & Mennen (1982) power prediction method with
  Holtrop's (1984) re-analysis (``revision="1984"``, the default) or as first published
  (``revision="1982"``); every component is available from
  :meth:`HoltropMennen.components`;
* :class:`Ittc57`, the quick estimate ``R = 1/2 rho S u|u| ((1+k) C_F + C_R + C_A)``
  on the ITTC-1957 model-ship correlation line;
* :func:`surge_added_mass`, Söding's (1982) estimate ``2.7 rho V**(5/3) / L**2``.

Both curves are :class:`~fuzzyship.curves.ResistanceCurve` objects, so they can be
given to :class:`~fuzzyship.model.SurgeModel` directly, or tabulated first
(:meth:`HoltropMennen.tabulate`). ``docs/holtrop.md`` lists every equation with its
source, the reproduced worked examples and where the printed numbers and the formulas
disagree.

References
----------
.. [HM82] J. Holtrop and G. G. J. Mennen, "An approximate power prediction method",
   International Shipbuilding Progress 29(335), 1982, pp. 166-170.
.. [H84] J. Holtrop, "A statistical re-analysis of resistance and propulsion data",
   International Shipbuilding Progress 31(363), 1984, pp. 272-276.
.. [ITTC57] ITTC 1957 model-ship correlation line, ITTC Recommended Procedure
   7.5-02-02-02 (Resistance Test), C_F = 0.075/(log10 Re - 2)**2.
.. [ITTC11] ITTC Recommended Procedure 7.5-02-01-03, "Fresh Water and Seawater
   Properties", 2011: sea water at 15 degC, salinity 35 g/kg, nu = 1.18831e-6 m^2/s.
.. [S82] H. Söding, "Prediction of ship steering capabilities", Schiffstechnik 29,
   1982, pp. 3-29.
"""

from __future__ import annotations

import math
import re
import sys
import warnings
from dataclasses import dataclass, field, fields
from types import MappingProxyType

import numpy as np

from .curves import LineExtrema, ResistanceCurve, TabulatedResistance
from .errors import ParameterError, check_finite, check_real

__all__ = [
    "GRAVITY",
    "SEA_WATER_DENSITY",
    "SEA_WATER_VISCOSITY",
    "ITTC57_MIN_REYNOLDS",
    "VALIDITY_RANGES",
    "PARTICULAR_UNITS",
    "SURGE_ADDED_MASS_SHARE",
    "HullParticularsWarning",
    "ittc57_friction_coefficient",
    "HoltropMennenComponents",
    "HoltropMennen",
    "Ittc57",
    "surge_added_mass",
]

#: Standard acceleration of gravity [m/s^2].
GRAVITY = 9.80665
#: Sea-water density [kg/m^3], the fuzzyship default (``propeller.water_density``).
SEA_WATER_DENSITY = 1025.0
#: Kinematic viscosity of sea water at 15 degC, 35 g/kg [m^2/s] ([ITTC11], 1.18831e-6).
SEA_WATER_VISCOSITY = 1.1883e-6
#: Below this Reynolds number [-] the ITTC-1957 line is evaluated at it, see
#: :func:`ittc57_friction_coefficient`.
ITTC57_MIN_REYNOLDS = 1.0e5
# Ittc57: a negative C_A must leave the total coefficient > 0 up to this Reynolds number
# [-], beyond any ship's (400 m at 25 m/s: 8.4e9)
_ITTC57_TOP_REYNOLDS = 1.0e10

#: Range of validity of the Holtrop-Mennen method: the envelope of the per-ship-type
#: limits commonly quoted with [HM82] (``docs/holtrop.md``), ``(low, high)``.
VALIDITY_RANGES = MappingProxyType({
    "Fn": (0.0, 0.45),  # Froude number u/sqrt(g L) [-]
    "C_P": (0.55, 0.85),  # prismatic coefficient [-]
    "L/B": (3.9, 9.5),  # length-beam ratio [-]
    "B/T": (2.1, 4.0),  # beam-draught ratio [-]
})

_REVISIONS = ("1982", "1984")
_CORRELATION_SURFACES = ("hull", "hull+appendages")
#: The unit of every argument of :class:`HoltropMennen` and :class:`Ittc57` that is a
#: number: they are these units always, in a config too, whatever its ``units:`` says.
PARTICULAR_UNITS = MappingProxyType({
    "length": "m", "beam": "m", "draught_fore": "m", "draught_aft": "m",
    "displacement": "m^3", "lcb": "% of L", "midship_coefficient": "-",
    "waterplane_coefficient": "-", "bulb_area": "m^2", "bulb_centre": "m",
    "transom_area": "m^2", "appendage_area": "m^2", "appendage_factor": "-",
    "stern_coefficient": "-", "wetted_surface": "m^2", "half_entrance_angle": "deg",
    "water_density": "kg/m^3", "kinematic_viscosity": "m^2/s", "gravity": "m/s^2",
    "form_factor": "-", "residuary_coefficient": "-", "correlation_allowance": "-",
})
_REQUIRED = {name: PARTICULAR_UNITS[name] for name in (  # in signature order
    "length", "beam", "draught_fore", "draught_aft", "displacement", "lcb",
    "midship_coefficient", "waterplane_coefficient")}


class HullParticularsWarning(UserWarning):
    """A hull particular or speed lies outside the range of validity of the method.

    The result is still computed (the regression is extrapolated); the message names
    the parameter, its value and the range.
    """


def _outside(name: str, symbol: str, value: float, low: float, high: float, what: str) -> None:
    warnings.warn(
        f"{what}: {name} {symbol} = {value:.6g} is outside the method's range of validity "
        f"[{low:g}, {high:g}]; the regression is extrapolated",
        HullParticularsWarning, stacklevel=4,
    )


def ittc57_friction_coefficient(reynolds):
    """ITTC-1957 model-ship correlation line ``C_F = 0.075/(log10 Re - 2)**2`` [-].

    Parameters
    ----------
    reynolds : array_like
        Reynolds number ``u L / nu`` [-], >= 0.

    Returns
    -------
    numpy.ndarray
        C_F [-]. Below :data:`ITTC57_MIN_REYNOLDS` (1e5) the line is evaluated at 1e5:
        the line is singular at Re = 100 and meant for turbulent flow, and holding
        C_F constant keeps ``u**2 C_F`` finite, odd and increasing down to u = 0.
    """
    re = np.maximum(np.abs(np.asarray(reynolds, dtype=float)), ITTC57_MIN_REYNOLDS)
    return 0.075 / (np.log10(re) - 2.0) ** 2


#: The hump term of R_W, ``H = c15 * share * exp(-alpha Fn**-beta)``: ``(share, alpha,
#: beta)`` of [H84] (m4, share 0.4) and of [HM82] (m2, share C_P**2, marked None).
_HUMP_1984 = (0.4, 0.034, 3.29)
_HUMP_1982 = (None, 0.1, 2.0)
#: The Froude numbers [-] that bound [H84]'s low-speed formula R_W-A from above and its
#: high-speed one R_W-B from below; R_W is interpolated linearly between them.
_LOW_FROUDE_TOP, _HIGH_FROUDE_BOTTOM = 0.4, 0.55

# -- derivative bounds (docs/holtrop.md, "Certified lines") ------------------------------

# relative safety factor on every derivative bound: it covers the rounding of the
# bound's own evaluation, many orders of magnitude above it
_BOUND_SAFETY = 1.0 + 1e-6
# geometric pieces of the Froude-number interval per e-fold, for the wave term's bound
_WAVE_PIECES_PER_EFOLD = 500
_WAVE_MAX_PIECES = 4000
# below this Froude number the wave term's bound is one monotone piece down to Fn = 0
_WAVE_SMALL_FROUDE = 0.05


def _speed_span(u_a, u_b) -> tuple[float, float]:
    """The range of ``|u|`` [m/s] on ``[u_a, u_b]``: the curves are odd, so
    ``|R'(u)| = |R'(|u|)|``. A ParameterError unless the ends are finite and in order."""
    u_a, u_b = (float(check_finite(name, x)) for name, x in (("u_a", u_a), ("u_b", u_b)))
    if not u_a <= u_b:
        raise ParameterError(f"interval [{u_a!r}, {u_b!r}] m/s must have u_a <= u_b")
    top = max(abs(u_a), abs(u_b))
    return (0.0 if u_a <= 0.0 <= u_b else min(abs(u_a), abs(u_b))), top


def _friction_slope(scale: float, low: float, high: float, length: float,
                    viscosity: float) -> float:
    """Bound on ``d/du [scale u**2 C_F(u L/nu)]`` [N s/m] for ``low <= u <= high``.

    The derivative ``scale (2 u C_F + u**2 C_F')`` lies in ``[0, 2 scale u C_F]``:
    ``C_F' <= 0``, and ``u |C_F'| = 0.15/(x**3 ln 10) < 2 C_F = 0.15/x**2`` for
    ``x = log10 Re - 2 >= 3``. ``u C_F`` increases with u (its derivative is
    ``C_F (1 - 2/(x ln 10)) > 0``), so its largest value is at ``high``.
    """
    reynolds = high * length / viscosity
    if not math.isfinite(reynolds):  # C_F would read 0 at an overflowed Re
        return math.inf
    return 2.0 * abs(scale) * high * float(ittc57_friction_coefficient(reynolds))


def _exponential_wave_slope(coefficient, m, d, hump, alpha, beta, lam, f1, f2) -> float:
    """Bound on ``|dR/dFn|`` for ``R = coefficient exp(E(Fn))`` on ``[f1, f2]``,
    ``E = m Fn**d + H(Fn) cos(lam Fn**-2)``, ``H = hump exp(-alpha Fn**-beta)``.

    Each factor of ``R |E'|`` is monotone in Fn, so on a piece ``[p, q]`` its sup is
    bounded by the factors' values at the piece's ends; the interval is cut into
    geometric pieces. Below :data:`_WAVE_SMALL_FROUDE` (and where ``R |E'|`` with
    ``H <= |hump|`` is increasing, ``m < 0``) one piece reaches down to Fn = 0, bounded
    by its value at the piece's top (docs/holtrop.md).
    """
    coefficient, hump, lam = abs(coefficient), abs(hump), abs(lam)
    if f2 <= 0.0 or coefficient == 0.0:
        return 0.0
    powers = (1.0 - d, beta + 1.0, 3.0)  # the f**-p of the three terms of |E'|
    weights = (abs(m * d), hump * alpha * beta, 2.0 * lam * hump)
    out = 0.0
    start = f1
    if f1 < _WAVE_SMALL_FROUDE:
        if not (m < 0.0 and d < 0.0):
            return math.inf  # no bound down to Fn = 0: E' is not damped there
        # exp(m f**d) f**-p increases with f below (|m d|/p)**(1/-d)
        top = min(f2, _WAVE_SMALL_FROUDE,
                  min((abs(m * d) / p) ** (1.0 / -d) for p in powers))
        if not top > 0.0:
            return math.inf
        # in logarithms: at tiny Fn, f**-p overflows long before exp(m f**d) underflows
        exponent = m * top ** d + hump + math.log(coefficient)
        out = sum(math.exp(exponent + math.log(w) - p * math.log(top))
                  for w, p in zip(weights, powers, strict=True) if w > 0.0)
        start = top
    if f2 > start:
        n = int(min(_WAVE_MAX_PIECES,
                    max(1, math.ceil(_WAVE_PIECES_PER_EFOLD * math.log(f2 / start)))))
        ends = np.geomspace(start, f2, n + 1)
        p, q = ends[:-1], ends[1:]
        h_top = hump * np.exp(-alpha * q ** -beta)  # |H| is largest at the piece's top
        e_top = np.maximum(m * p ** d, m * q ** d) + h_top
        de = (weights[0] * p ** -powers[0] + alpha * beta * h_top * p ** -powers[1]
              + 2.0 * lam * h_top * p ** -powers[2])
        out = max(out, float(np.max(coefficient * np.exp(e_top) * de)))
    return out


def _number(problems, name, value, unit, *, required=False):
    """Append a problem unless ``value`` is a finite real number; return it or None."""
    if value is None:
        if required:
            problems.append(f"{name} [{unit}] is required but missing")
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        problems.append(f"{name} [{unit}] must be a real number, got {value!r}")
        return None
    v = float(value)
    if not math.isfinite(v):
        problems.append(f"{name} [{unit}] must be finite, got {value!r}")
        return None
    return v


def _raise(problems, what, arguments=()):
    """Raise every problem at once; each that starts with one of ``arguments`` (the
    names of the inputs) is about that argument (``ParameterError.arguments``)."""
    if problems:
        lines = "\n".join(f"  - {p}" for p in problems)
        error = ParameterError(f"{what}: {len(problems)} invalid input(s):\n{lines}")
        error.arguments = tuple((_argument_of(p, arguments), p) for p in problems)
        raise error


def _argument_of(problem: str, arguments) -> str | None:
    """The argument a problem is about: ``'beam [m] must be > 0'``, ``'bulb_centre h_B
    [m] ...'`` and ``'revision must be ...'`` name theirs; ``'length of run L_R ...'``
    and ``'block coefficient C_B ...'`` relate several."""
    head, _, rest = problem.partition(" ")
    if head in arguments and re.match(r"(\S+ )?\[|must ", rest):
        return head
    return None


def _init_names(obj) -> tuple[str, ...]:
    return tuple(f.name for f in fields(obj) if f.init)


@dataclass(frozen=True)
class HoltropMennenComponents:
    """Resistance components of :meth:`HoltropMennen.components` at speeds ``u``.

    Every force [N] has the shape of ``u`` and the sign of ``u`` (odd extension), so that
    ``total = form_factor*frictional + appendage + wave + bulb + transom + correlation``
    holds at every speed. Symbols of [HM82] in brackets.
    """

    speed: np.ndarray  # u [m/s]
    froude: np.ndarray  # Fn = |u|/sqrt(g L) [-]
    reynolds: np.ndarray  # Re = |u| L/nu [-]
    friction_coefficient: np.ndarray  # C_F, ITTC-1957 [-]
    form_factor: float  # 1+k1 [-]
    wetted_surface: float  # S [m^2]
    correlation_coefficient: float  # C_A [-]
    frictional: np.ndarray  # R_F = 1/2 rho u^2 S C_F, without 1+k1 [N]
    appendage: np.ndarray  # R_APP [N]
    wave: np.ndarray  # R_W [N]
    bulb: np.ndarray  # R_B [N]
    transom: np.ndarray  # R_TR [N]
    correlation: np.ndarray  # R_A [N]
    total: np.ndarray  # R [N]

    @property
    def viscous(self) -> np.ndarray:
        """``(1+k1) R_F`` [N]."""
        return self.form_factor * self.frictional


@dataclass(frozen=True)
class HoltropMennen(ResistanceCurve):
    """Calm-water resistance R(u) [N] by the Holtrop-Mennen method.

    ``R = R_F (1+k1) + R_APP + R_W + R_B + R_TR + R_A`` ([HM82] eq. 1), extended to
    astern speeds as an odd function, ``R(-u) = -R(u)``, like the other curves.

    Parameters
    ----------
    length : float
        Length on the waterline L [m], > 0.
    beam : float
        Moulded breadth B [m], > 0.
    draught_fore, draught_aft : float
        Moulded draughts at the forward and aft perpendiculars T_F, T_A [m], > 0; the
        method uses their mean T.
    displacement : float
        Moulded displacement volume [m^3], > 0.
    lcb : float
        Longitudinal centre of buoyancy [% of L], forward of 0.5 L positive.
    midship_coefficient : float
        C_M [-], in (0, 1].
    waterplane_coefficient : float
        C_WP [-], in (0, 1].
    bulb_area : float, optional
        Transverse area of the bulbous bow A_BT [m^2] where the still-water surface
        meets the stem, >= 0 (default 0: no bulb).
    bulb_centre : float, optional
        Height h_B [m] of the centre of A_BT above the keel; required when
        ``bulb_area > 0``, and below ``T_F - 0.25 sqrt(A_BT)``.
    transom_area : float, optional
        Immersed transom area at rest A_T [m^2], >= 0 and below ``B T C_M``.
    appendage_area : float, optional
        Wetted area of the appendages S_APP [m^2], >= 0 (default 0).
    appendage_factor : float, optional
        Equivalent appendage form factor 1+k2 [-], >= 1; required when
        ``appendage_area > 0`` ([HM82] table of 1+k2 values, e.g. 1.3-1.5 for a rudder
        behind the stern).
    stern_coefficient : float, optional
        C_stern [-]: -25 pram with gondola, -10 V-shaped sections, 0 normal sections
        (default), +10 U-shaped sections with Hogner stern.
    wetted_surface : float, optional
        Wetted area of the bare hull S [m^2]; None (default) uses Holtrop's estimate.
    half_entrance_angle : float, optional
        Half angle of entrance of the waterline i_E [deg], in (0, 90); None (default)
        uses Holtrop's estimate.
    water_density : float, optional
        rho [kg/m^3], default 1025.
    kinematic_viscosity : float, optional
        nu [m^2/s], default 1.1883e-6, sea water at 15 degC ([ITTC11]).
    gravity : float, optional
        g [m/s^2], default 9.80665.
    revision : {'1984', '1982'}, optional
        ``'1984'`` (default): the form factor and wave resistance of Holtrop (1984),
        with the Fn > 0.55 formula and the interpolation for 0.4 < Fn < 0.55. ``'1982'``:
        the method as printed in [HM82], one wave-resistance formula for all speeds.
        Everything else is [HM82] in both; ``docs/holtrop.md`` lists the equations.
    correlation_surface : {'hull', 'hull+appendages'}, optional
        Area on which C_A acts: ``'hull'`` (default), ``R_A = 1/2 rho u^2 S C_A`` as the
        formula is printed; ``'hull+appendages'``, on ``S + S_APP``, as both papers'
        worked examples evidently computed it (``docs/holtrop.md``).

    Raises
    ------
    ParameterError
        Naming every bad, missing or inconsistent input at once.

    Warns
    -----
    HullParticularsWarning
        If C_P, L/B or B/T lie outside :data:`VALIDITY_RANGES` (when constructed), or
        a speed beyond Fn = 0.45 is evaluated.

    Notes
    -----
    Evaluating the curve (``__call__``) warns at most once per hull for speeds beyond
    Fn = 0.45 (the message names the speed limit, so Python shows it once);
    :meth:`components` and :meth:`tabulate` warn with the largest Froude number met.
    """

    length: float | None = None
    beam: float | None = None
    draught_fore: float | None = None
    draught_aft: float | None = None
    displacement: float | None = None
    lcb: float | None = None
    midship_coefficient: float | None = None
    waterplane_coefficient: float | None = None
    bulb_area: float = 0.0
    bulb_centre: float | None = None
    transom_area: float = 0.0
    appendage_area: float = 0.0
    appendage_factor: float | None = None
    stern_coefficient: float = 0.0
    wetted_surface: float | None = None
    half_entrance_angle: float | None = None
    water_density: float = SEA_WATER_DENSITY
    kinematic_viscosity: float = SEA_WATER_VISCOSITY
    gravity: float = GRAVITY
    revision: str = "1984"
    correlation_surface: str = "hull"
    _c: MappingProxyType = field(init=False, repr=False, compare=False)

    # -- construction -------------------------------------------------------------------

    def __post_init__(self):
        what = "HoltropMennen"
        problems: list[str] = []
        v = {name: _number(problems, name, getattr(self, name), unit, required=True)
             for name, unit in _REQUIRED.items()}
        optional = {name: PARTICULAR_UNITS[name] for name in (
            "bulb_area", "bulb_centre", "transom_area", "appendage_area", "appendage_factor",
            "stern_coefficient", "wetted_surface", "half_entrance_angle", "water_density",
            "kinematic_viscosity", "gravity")}
        for name, unit in optional.items():
            v[name] = _number(problems, name, getattr(self, name), unit)
        positive = ("length", "beam", "draught_fore", "draught_aft", "displacement",
                    "water_density", "kinematic_viscosity", "gravity", "wetted_surface")
        for name in positive:
            if v[name] is not None and v[name] <= 0:
                problems.append(f"{name} [{_unit(name)}] must be > 0, got {v[name]!r}")
        for name in ("bulb_area", "transom_area", "appendage_area", "bulb_centre"):
            if v[name] is not None and v[name] < 0:
                problems.append(f"{name} [{_unit(name)}] must be >= 0, got {v[name]!r}")
        for name in ("midship_coefficient", "waterplane_coefficient"):
            if v[name] is not None and not 0 < v[name] <= 1:
                problems.append(f"{name} [-] must be in (0, 1], got {v[name]!r}")
        if v["stern_coefficient"] is not None and not -25 <= v["stern_coefficient"] <= 10:
            problems.append(f"stern_coefficient C_stern [-] must be in [-25, 10] (-25 pram "
                            "with gondola, -10 V-shaped sections, 0 normal, +10 U-shaped "
                            f"with Hogner stern), got {v['stern_coefficient']!r}")
        if v["appendage_factor"] is not None and v["appendage_factor"] < 1:
            problems.append(f"appendage_factor 1+k2 [-] must be >= 1, got "
                            f"{v['appendage_factor']!r}")
        if (v["appendage_area"] or 0) > 0 and self.appendage_factor is None:
            problems.append("appendage_factor 1+k2 [-] is required when appendage_area > 0")
        if v["half_entrance_angle"] is not None and not 0 < v["half_entrance_angle"] < 90:
            problems.append(f"half_entrance_angle [deg] must be in (0, 90), got "
                            f"{v['half_entrance_angle']!r}")
        if self.revision not in _REVISIONS:
            problems.append(f"revision must be '1982' or '1984', got {self.revision!r}")
        if self.correlation_surface not in _CORRELATION_SURFACES:
            problems.append(f"correlation_surface must be 'hull' or 'hull+appendages', got "
                            f"{self.correlation_surface!r}")
        if (v["bulb_area"] or 0) > 0 and self.bulb_centre is None:
            problems.append("bulb_centre h_B [m] is required when bulb_area > 0")
        _raise(problems, what, _init_names(self))
        for name in ("bulb_area", "transom_area", "appendage_area", "stern_coefficient"):
            object.__setattr__(self, name, float(v[name]))
        for name in (*_REQUIRED, "water_density", "kinematic_viscosity", "gravity"):
            object.__setattr__(self, name, float(v[name]))
        for name in ("bulb_centre", "appendage_factor", "wetted_surface",
                     "half_entrance_angle"):
            if v[name] is not None:
                object.__setattr__(self, name, float(v[name]))
        c = self._derive(problems)
        _raise(problems, what, _init_names(self))
        object.__setattr__(self, "_c", MappingProxyType(c))
        for symbol, value in (("C_P", c["C_P"]), ("L/B", c["L/B"]), ("B/T", c["B/T"])):
            low, high = VALIDITY_RANGES[symbol]
            if not low <= value <= high:
                name = {"C_P": "prismatic coefficient", "L/B": "length-beam ratio",
                        "B/T": "beam-draught ratio"}[symbol]
                _outside(name, symbol, value, low, high, what)

    def _derive(self, problems) -> dict:
        """The speed-independent quantities of the method, named as in the papers."""
        L, B, V = self.length, self.beam, self.displacement
        T_F, T_A = self.draught_fore, self.draught_aft
        T = 0.5 * (T_F + T_A)
        C_M, C_WP, lcb = self.midship_coefficient, self.waterplane_coefficient, self.lcb
        A_BT, A_T = self.bulb_area, self.transom_area
        h_B = self.bulb_centre if self.bulb_centre is not None else 0.0
        c = {"T": T, "L/B": L / B, "B/T": B / T}
        C_B = V / (L * B * T)
        C_P = C_B / C_M
        c.update(C_B=C_B, C_P=C_P)
        # a dimension in mm or a displacement in kg moves C_B by about 1000: name them
        units = (" (length, beam and draughts in m, displacement in m^3: a dimension in mm "
                 "makes C_B about 1000 times too small, a displacement in kg about 1000 "
                 "times too large)")
        if not 0 < C_B <= 1:
            problems.append(f"block coefficient C_B = displacement/(L B T) = {C_B:.6g} must "
                            f"be in (0, 1]; check displacement [m^3] and the dimensions"
                            + units)
        elif not 0.25 < C_P < 1:
            problems.append(f"prismatic coefficient C_P = C_B/C_M = {C_P:.6g} must be in "
                            f"(0.25, 1) for the length of run L_R, with C_B = {C_B:.6g}; "
                            "check displacement [m^3], the dimensions and C_M"
                            + (units if C_P <= 0.25 else ""))
        if C_WP is not None and 0 < C_B <= 1 and 0 < C_WP < C_B:
            # possible only for sections wider below the waterline than at it: more
            # likely a C_WP left over from another displacement
            warnings.warn(
                f"HoltropMennen: waterplane_coefficient C_WP = {C_WP!r} is below the block "
                f"coefficient C_B = {C_B:.6g}, so the hull's volume does not fit in its "
                "waterplane times its draught (C_B/C_WP > 1: sections wider below the "
                "waterline than at it); check C_WP, which Holtrop's wetted-surface estimate "
                "uses", HullParticularsWarning, stacklevel=4)
        if self.revision == "1982" and not C_P < 0.95:
            problems.append(f"prismatic coefficient C_P = {C_P:.6g} must be < 0.95 for the "
                            "1982 form factor (0.95 - C_P)**-0.521448")
        if A_T >= B * T * C_M:
            problems.append(f"transom_area A_T [m^2] = {A_T!r} must be smaller than the "
                            f"midship section area B T C_M = {B * T * C_M:.6g} m^2")
        if A_BT > 0 and not T_F - h_B - 0.25 * math.sqrt(A_BT) > 0:
            problems.append(f"bulb_centre h_B [m] = {h_B!r} must be below "
                            f"T_F - 0.25 sqrt(A_BT) = {T_F - 0.25 * math.sqrt(A_BT):.6g} m "
                            "(the bulb must be immersed)")
        if A_BT > 0 and not T_F - 1.5 * h_B != 0:
            problems.append(f"bulb_centre h_B [m] = {h_B!r} must differ from T_F/1.5 "
                            "(P_B = 0.56 sqrt(A_BT)/(T_F - 1.5 h_B))")
        if self.revision == "1984" and not L / B > 2:
            problems.append(f"length-beam ratio L/B = {L / B:.6g} must be > 2 for c17 "
                            "(L/B - 2)**1.40692")
        if problems:
            return c
        # length of run [HM82]
        L_R = L * (1 - C_P + 0.06 * C_P * lcb / (4 * C_P - 1))
        c["L_R"] = L_R
        if not L_R > 0:
            problems.append(f"length of run L_R = {L_R:.6g} m must be > 0; check lcb "
                            f"[% of L] = {lcb!r}")
            return c
        # form factor 1+k1
        if self.revision == "1982":
            TL = T / L
            if TL > 0.05:
                c12 = TL ** 0.2228446
            elif TL > 0.02:
                c12 = 48.20 * (TL - 0.02) ** 2.078 + 0.479948
            else:
                c12 = 0.479948
            c13 = 1 + 0.003 * self.stern_coefficient
            base = 1 - C_P + 0.0225 * lcb
            if not base > 0:
                problems.append(f"1 - C_P + 0.0225 lcb = {base:.6g} must be > 0 for the 1982 "
                                f"form factor; check lcb [% of L] = {lcb!r}")
                return c
            k1 = c13 * (0.93 + c12 * (B / L_R) ** 0.92497 * (0.95 - C_P) ** -0.521448
                        * base ** 0.6906)
            c.update(c12=c12, c13=c13)
        else:
            c14 = 1 + 0.011 * self.stern_coefficient
            k1 = 0.93 + 0.487118 * c14 * (B / L) ** 1.06806 * (T / L) ** 0.46106 \
                * (L / L_R) ** 0.121563 * (L ** 3 / V) ** 0.36486 * (1 - C_P) ** -0.604247
            c["c14"] = c14
        c["1+k1"] = k1
        if not k1 > 0:
            problems.append(f"form factor 1+k1 = {k1:.6g} must be > 0; check "
                            f"stern_coefficient = {self.stern_coefficient!r}")
        # wetted surface [HM82]
        if self.wetted_surface is None:
            S = L * (2 * T + B) * math.sqrt(C_M) * (
                0.453 + 0.4425 * C_B - 0.2862 * C_M - 0.003467 * B / T + 0.3696 * C_WP
            ) + 2.38 * A_BT / C_B
            if not S > 0:
                problems.append(f"Holtrop's wetted surface estimate S = {S:.6g} m^2 is not "
                                "> 0; give wetted_surface")
        else:
            S = self.wetted_surface
        c["S"] = S
        # half angle of entrance [HM82]
        if self.half_entrance_angle is None:
            run = 1 - C_P - 0.0225 * lcb
            if not run > 0:
                problems.append(f"1 - C_P - 0.0225 lcb = {run:.6g} must be > 0 for the "
                                "entrance angle estimate; give half_entrance_angle")
                return c
            i_E = 1 + 89 * math.exp(
                -(L / B) ** 0.80856 * (1 - C_WP) ** 0.30484 * run ** 0.6367
                * (L_R / B) ** 0.34574 * (100 * V / L ** 3) ** 0.16302
            )
            if not i_E < 90:  # C_WP = 1: c1 has (90 - i_E)**-1.37565
                problems.append(f"Holtrop's entrance angle estimate i_E = {i_E:.6g} deg is "
                                f"not below 90 (waterplane_coefficient C_WP = {C_WP!r}); "
                                "give half_entrance_angle")
                return c
        else:
            i_E = self.half_entrance_angle
        c["i_E"] = i_E
        # wave resistance coefficients
        BL = B / L
        c7 = 0.229577 * BL ** 0.33333 if BL < 0.11 else (BL if BL < 0.25 else
                                                           0.5 - 0.0625 * L / B)
        c1 = 2223105 * c7 ** 3.78613 * (T / B) ** 1.07961 * (90 - i_E) ** -1.37565
        c3 = (0.56 * A_BT ** 1.5 / (B * T * (0.31 * math.sqrt(A_BT) + T_F - h_B))
              if A_BT > 0 else 0.0)
        c2 = math.exp(-1.89 * math.sqrt(c3))
        c5 = 1 - 0.8 * A_T / (B * T * C_M)
        lam = 1.446 * C_P - 0.03 * L / B if L / B < 12 else 1.446 * C_P - 0.36
        c16 = (8.07981 * C_P - 13.8673 * C_P ** 2 + 6.984388 * C_P ** 3 if C_P < 0.8
               else 1.73014 - 0.7067 * C_P)
        m1 = 0.0140407 * L / T - 1.75254 * V ** (1 / 3) / L - 4.79323 * B / L - c16
        slender = L ** 3 / V
        upper = 1727.0 if self.revision == "1982" else 1726.91
        if slender < 512:
            c15 = -1.69385
        elif slender < upper:
            c15 = -1.69385 + (L / V ** (1 / 3) - 8) / 2.36
        else:
            c15 = 0.0
        c.update(c1=c1, c2=c2, c3=c3, c5=c5, c7=c7, c15=c15, c16=c16, m1=m1, lambda_=lam,
                 d=-0.9)
        if not m1 < 0:
            problems.append(f"the particulars give m1 = {m1:.6g} >= 0 (L/T = {L / T:.6g}), "
                            "so the wave resistance would not vanish at low speed")
        if self.revision == "1984":
            c["c17"] = 6919.3 * C_M ** -1.3346 * (V / L ** 3) ** 2.00977 \
                * (L / B - 2) ** 1.40692
            c["m3"] = -7.2035 * BL ** 0.326869 * (T / B) ** 0.605375
        # bulb, transom and correlation allowance [HM82]
        c["P_B"] = 0.56 * math.sqrt(A_BT) / (T_F - 1.5 * h_B) if A_BT > 0 else 0.0
        # the bulb's immersion in Fn_i = u/sqrt(g (T_F - h_B - 0.25 sqrt(A_BT)) + 0.15 u^2)
        c["bulb_depth"] = T_F - h_B - 0.25 * math.sqrt(A_BT) if A_BT > 0 else 0.0
        # R_W = c1 (or c17) * wave_scale * exp(...)
        c["wave_scale"] = c2 * c5 * V * self.water_density * self.gravity
        # where C_A acts: S, or S + S_APP (correlation_surface)
        c["correlation_area"] = S + (self.appendage_area
                                     if self.correlation_surface != "hull" else 0.0)
        c["transom_speed"] = (math.sqrt(2 * self.gravity * A_T / (B + B * C_WP))
                              if A_T > 0 else 0.0)  # u / Fn_T [m/s]
        c4 = T_F / L if T_F / L <= 0.04 else 0.04
        c["c4"] = c4
        c["C_A"] = (0.006 * (L + 100) ** -0.16 - 0.00205
                    + 0.003 * math.sqrt(L / 7.5) * C_B ** 4 * c2 * (0.04 - c4))
        return c

    # -- derived quantities ---------------------------------------------------------------

    @property
    def coefficients(self) -> MappingProxyType:
        """Speed-independent quantities, keyed by their symbols in the papers.

        ``T``, ``C_B``, ``C_P``, ``L_R`` [m], ``1+k1``, ``S`` [m^2], ``i_E`` [deg],
        ``c1``-``c17``, ``m1``, ``m3``, ``lambda_``, ``d``, ``P_B``, ``C_A``,
        ``transom_speed`` (u/Fn_T [m/s]), ``L/B``, ``B/T``; read-only.
        """
        return self._c

    @property
    def form_factor(self) -> float:
        """1+k1 [-]."""
        return self._c["1+k1"]

    @property
    def hull_wetted_surface(self) -> float:
        """S [m^2]: ``wetted_surface`` if given, else Holtrop's estimate."""
        return self._c["S"]

    @property
    def mass(self) -> float:
        """Displacement mass ``rho * displacement`` [kg]."""
        return self.water_density * self.displacement

    @property
    def max_valid_speed(self) -> float:
        """Speed [m/s] of the upper Froude number of :data:`VALIDITY_RANGES`."""
        return VALIDITY_RANGES["Fn"][1] * math.sqrt(self.gravity * self.length)

    @property
    def kink_speeds(self) -> tuple[float, ...]:
        """Speeds > 0 [m/s] where dR/du jumps: Fn = 0.4 and 0.55 (1984), Fn_T = 5
        (transom), Re = 1e5 (:func:`ittc57_friction_coefficient`)."""
        root = math.sqrt(self.gravity * self.length)
        kinks = [ITTC57_MIN_REYNOLDS * self.kinematic_viscosity / self.length]
        if self.revision == "1984":
            kinks += [_LOW_FROUDE_TOP * root, _HIGH_FROUDE_BOTTOM * root]
        if self.transom_area > 0:
            kinks.append(5.0 * self._c["transom_speed"])
        return tuple(sorted(kinks))

    def froude_number(self, u):
        """Fn = |u|/sqrt(g L) [-] of speeds ``u`` [m/s]."""
        return np.abs(check_real("u", u)) / math.sqrt(self.gravity * self.length)

    # -- evaluation -------------------------------------------------------------------------

    def _exponent(self, fn, m):
        """``m Fn**d + m_2,4 cos(lambda Fn**-2)`` for Fn > 0 (eqs. of R_W)."""
        c = self._c
        with np.errstate(over="ignore", divide="ignore"):
            share, alpha, beta = self._hump()
            hump = share * np.exp(-alpha * fn ** -beta)  # m2 (1982) or m4 (1984)
            # hump underflows to exactly 0 long before lambda/Fn**2 overflows
            wave = np.where(hump == 0.0, 0.0, hump * np.cos(c["lambda_"] * np.minimum(
                fn ** -2.0, 1e300)))
        return m * fn ** c["d"] + wave

    def _hump(self) -> tuple[float, float, float]:
        """``(c15 share, alpha, beta)`` of the hump term ``H = c15 share exp(-alpha
        Fn**-beta)`` of this revision."""
        share, alpha, beta = _HUMP_1982 if self.revision == "1982" else _HUMP_1984
        c = self._c
        return c["c15"] * (c["C_P"] ** 2 if share is None else share), alpha, beta

    def _wave(self, fn):
        """R_W [N] at Froude numbers ``fn`` >= 0."""
        c = self._c
        scale = c["wave_scale"]
        out = np.zeros_like(fn)
        pos = fn > 0
        f = fn[pos]
        if self.revision == "1982":
            out[pos] = c["c1"] * scale * np.exp(self._exponent(f, c["m1"]))
            return out

        lo, hi = _LOW_FROUDE_TOP, _HIGH_FROUDE_BOTTOM

        def low(x):  # R_W-A, Fn <= 0.4
            return c["c1"] * scale * np.exp(self._exponent(x, c["m1"]))

        def high(x):  # R_W-B, Fn >= 0.55
            return c["c17"] * scale * np.exp(self._exponent(x, c["m3"]))

        r = np.empty_like(f)
        a, b = f <= lo, f >= hi
        mid = ~(a | b)
        r[a] = low(f[a])
        r[b] = high(f[b])
        if np.any(mid):
            ra, rb = low(np.array([lo])), high(np.array([hi]))
            # [H84] as printed: (10 Fn - 4)/1.5 = (Fn - 0.4)/(0.55 - 0.4)
            r[mid] = ra + (10 * f[mid] - 4) * (rb - ra) / 1.5
        out[pos] = r
        return out

    def _evaluate(self, u):
        """Every component at speeds ``u`` [m/s], odd in u."""
        c = self._c
        u = check_finite("u", u)  # a NaN speed would give a NaN force, silently
        a = np.abs(u)
        sign = np.sign(u)
        g, rho = self.gravity, self.water_density
        fn = a / math.sqrt(g * self.length)
        re = a * self.length / self.kinematic_viscosity
        cf = ittc57_friction_coefficient(re)
        q = 0.5 * rho * a ** 2  # dynamic pressure [Pa]
        r_f = q * c["S"] * cf
        r_app = q * self.appendage_area * (self.appendage_factor or 1.0) * cf
        r_w = self._wave(fn.ravel()).reshape(fn.shape)
        if self.bulb_area > 0:
            A = self.bulb_area
            fn_i = a / np.sqrt(g * c["bulb_depth"] + 0.15 * a ** 2)
            r_b = 0.11 * math.exp(-3 * c["P_B"] ** -2) * fn_i ** 3 * A ** 1.5 * rho * g \
                / (1 + fn_i ** 2)
        else:
            r_b = np.zeros_like(a)
        if self.transom_area > 0:
            fn_t = a / c["transom_speed"]
            c6 = np.where(fn_t < 5, 0.2 * (1 - 0.2 * fn_t), 0.0)
            r_tr = q * self.transom_area * c6
        else:
            r_tr = np.zeros_like(a)
        r_a = q * c["correlation_area"] * c["C_A"]
        total = c["1+k1"] * r_f + r_app + r_w + r_b + r_tr + r_a
        return dict(speed=u, froude=fn, reynolds=re, friction_coefficient=cf,
                    form_factor=c["1+k1"], wetted_surface=c["S"],
                    correlation_coefficient=c["C_A"], frictional=sign * r_f,
                    appendage=sign * r_app, wave=sign * r_w, bulb=sign * r_b,
                    transom=sign * r_tr, correlation=sign * r_a, total=sign * total)

    def _warn_froude(self, fn_max: float, *, with_value: bool) -> None:
        low, high = VALIDITY_RANGES["Fn"]
        if fn_max <= high:
            return
        if with_value:
            _outside("Froude number", "Fn", fn_max, low, high, "HoltropMennen")
        else:
            # once per hull and line of the user's code under Python's default filter:
            # the hull keeps its own registry and the warning names the first caller
            # outside fuzzyship, so a model's build, which evaluates R from half a
            # dozen places in the library, warns once
            frame = sys._getframe(1)
            while frame.f_back is not None and str(
                    frame.f_globals.get("__name__", "")).split(".")[0] == "fuzzyship":
                frame = frame.f_back
            warnings.warn_explicit(
                f"HoltropMennen: speeds above {self.max_valid_speed:.6g} m/s (Froude number "
                f"Fn > {high:g} for L = {self.length:g} m; the hull of B = {self.beam:g} m, "
                f"T = {0.5 * (self.draught_fore + self.draught_aft):g} m, displacement "
                f"{self.displacement:g} m^3) are outside the method's range of "
                f"validity [{low:g}, {high:g}]; the regression is extrapolated",
                HullParticularsWarning, frame.f_code.co_filename, frame.f_lineno,
                module=str(frame.f_globals.get("__name__", "")),
                registry=self.__dict__.setdefault("_warnings_shown", {}),
                module_globals=frame.f_globals,
            )

    def components(self, u) -> HoltropMennenComponents:
        """Every resistance component at speeds ``u`` [m/s].

        Parameters
        ----------
        u : array_like
            Speeds [m/s]; astern speeds give the negated components.

        Returns
        -------
        HoltropMennenComponents
            Forces [N] of the shape of ``u``, plus Fn, Re, C_F, 1+k1, S and C_A.
        """
        out = self._evaluate(u)
        if out["froude"].size:
            self._warn_froude(float(np.max(out["froude"])), with_value=True)
        return HoltropMennenComponents(**out)

    def __call__(self, u):
        """Total resistance R [N] at speeds ``u`` [m/s] (odd in u)."""
        out = self._evaluate(u)
        if out["froude"].size and np.max(out["froude"]) > VALIDITY_RANGES["Fn"][1]:
            self._warn_froude(math.inf, with_value=False)
        return out["total"]

    @property
    def certified(self) -> bool:
        """True: :meth:`slope_bound` bounds ``|dR/du|`` in closed form, so the line
        search is certified between its samples (``docs/holtrop.md``, "Certified
        lines")."""
        return True

    def slope_bound(self, u_a: float, u_b: float) -> float:
        """A bound ``L >= |dR/du|`` [N s/m] on ``[u_a, u_b]``, in closed form.

        The sum of a bound for each component: the friction-like terms from
        ``0 <= d/du (u**2 C_F) <= 2 u C_F``, increasing in u; the correlation, transom
        and bulb terms from their derivatives' largest values; the wave term from the
        monotone factors of ``R_W |E'|`` on geometric pieces of the Froude-number interval
        (exact slope on the 1984 interpolation, ``0.4 < Fn < 0.55``).
        ``docs/holtrop.md``, "Certified lines", derives each.

        Parameters
        ----------
        u_a, u_b : float
            Interval ends [m/s], finite, ``u_a <= u_b``; astern speeds are allowed (R is
            odd).

        Raises
        ------
        ParameterError
            For ends that are not finite or not in order, or speeds so large (near
            1e300 m/s) that no finite bound is left.
        """
        low, high = _speed_span(u_a, u_b)
        try:
            bound = self._slope_sum(low, high) * _BOUND_SAFETY
        except OverflowError:  # speeds near 1e300 m/s, where R itself is inf
            bound = math.inf
        if not math.isfinite(bound):  # m1, m3 < 0 keep R_W damped: only absurd speeds
            raise ParameterError(f"HoltropMennen: no finite bound on |dR/du| on "
                                 f"[{u_a!r}, {u_b!r}] m/s")
        return bound

    def _slope_sum(self, low: float, high: float) -> float:
        """The sum of the components' derivative bounds [N s/m] for ``low <= |u| <=
        high`` (:meth:`slope_bound`)."""
        c = self._c
        rho, g = self.water_density, self.gravity
        length, nu = self.length, self.kinematic_viscosity
        bound = _friction_slope(0.5 * rho * c["S"] * c["1+k1"], low, high, length, nu)
        appendages = 0.5 * rho * self.appendage_area * (self.appendage_factor or 1.0)
        bound += _friction_slope(appendages, low, high, length, nu)
        bound += rho * high * c["correlation_area"] * abs(c["C_A"])  # d/du (q S C_A)
        if self.transom_area > 0 and low < 5.0 * c["transom_speed"]:
            # 1/2 rho u^2 A_T 0.2 (1 - 0.2 u/u_T): 0.1 rho A_T |2 u - 0.6 u^2/u_T|
            top = min(high, 5.0 * c["transom_speed"])
            bound += 0.1 * rho * self.transom_area * max(2.0 * top,
                                                         0.6 * top ** 2 / c["transom_speed"])
        if self.bulb_area > 0:
            # K fn_i^3/(1 + fn_i^2): its slope in fn_i is <= 3 fn_i^2, and
            # d fn_i/du = g h/(g h + 0.15 u^2)^1.5 <= (g h)^-1/2
            A = self.bulb_area
            gh = g * c["bulb_depth"]
            fn_i = high / math.sqrt(gh + 0.15 * high ** 2)
            bound += (0.11 * math.exp(-3 * c["P_B"] ** -2) * A ** 1.5 * rho * g
                      * 3.0 * fn_i ** 2 / math.sqrt(gh))
        root = math.sqrt(g * length)
        return bound + self._wave_slope(low / root, high / root) / root

    def _wave_slope(self, f1: float, f2: float) -> float:
        """Bound on ``|dR_W/dFn|`` [N] for ``f1 <= Fn <= f2``."""
        c = self._c
        scale = c["wave_scale"]
        hump = (*self._hump(), c["lambda_"])
        if self.revision == "1982":
            return _exponential_wave_slope(c["c1"] * scale, c["m1"], c["d"], *hump, f1, f2)
        lo, hi = _LOW_FROUDE_TOP, _HIGH_FROUDE_BOTTOM
        out = 0.0
        if f1 < lo:
            out = _exponential_wave_slope(c["c1"] * scale, c["m1"], c["d"], *hump,
                                          f1, min(f2, lo))
        if f1 < hi and f2 > lo:  # the interpolation's exact slope
            ra, rb = self._wave(np.array([lo, hi]))
            out = max(out, abs(float(rb - ra)) / (hi - lo))
        if f2 > hi:
            out = max(out, _exponential_wave_slope(c["c17"] * scale, c["m3"], c["d"], *hump,
                                                   max(f1, hi), f2))
        return out

    def line_extrema(self, u_a, u_b, slope):
        """Max and min of ``R(u) - slope*u`` on ``[u_a, u_b]``.

        The base class's polished grid search, with the kinks of the curve
        (:attr:`kink_speeds`, and their negatives) added as candidates.

        Parameters
        ----------
        u_a, u_b : float
            Interval ends [m/s], ``u_a < u_b``.
        slope : float
            Slope of the line [N s/m].
        """
        ext = super().line_extrema(u_a, u_b, slope)
        kinks = np.array([s * k for k in self.kink_speeds for s in (1.0, -1.0)
                          if u_a < s * k < u_b] + ([0.0] if u_a < 0.0 < u_b else []))
        if kinks.size == 0:
            return ext
        g = self(kinks) - slope * kinks
        i, j = int(np.argmax(g)), int(np.argmin(g))
        argmax, gmax = (float(kinks[i]), float(g[i])) if g[i] > ext.max else (ext.argmax,
                                                                                 ext.max)
        argmin, gmin = (float(kinks[j]), float(g[j])) if g[j] < ext.min else (ext.argmin,
                                                                                 ext.min)
        return LineExtrema(argmax, gmax, argmin, gmin)

    def tabulate(self, speed_range, n: int = 101) -> TabulatedResistance:
        """The curve sampled into a :class:`~fuzzyship.curves.TabulatedResistance`.

        Parameters
        ----------
        speed_range : (float, float)
            ``(low, high)`` [m/s], low < high.
        n : int, optional
            Number of equally spaced speeds (default 101, >= 3); the kinks inside the
            range (:attr:`kink_speeds`) are added as extra points, so the table follows
            them.

        Returns
        -------
        TabulatedResistance
            Its PCHIP interpolant departs from R(u) between the points
            (``docs/holtrop.md`` gives the error for the example hull).
        """
        try:
            lo, hi = (float(x) for x in speed_range)
        except (TypeError, ValueError):
            raise ParameterError(
                f"speed_range must be a pair (low, high) [m/s], got {speed_range!r}"
            ) from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ParameterError(f"speed_range must be finite with low < high, got "
                                 f"{speed_range!r}")
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 3:
            raise ParameterError(f"n must be an integer >= 3, got {n!r}")
        kinks = [s * k for k in self.kink_speeds for s in (1.0, -1.0)]
        speed = np.unique(np.concatenate([np.linspace(lo, hi, int(n)),
                                          [k for k in kinks if lo < k < hi]]))
        self._warn_froude(float(np.max(self.froude_number(speed))), with_value=True)
        return TabulatedResistance(speed, self._evaluate(speed)["total"])


def _unit(name: str) -> str:
    return PARTICULAR_UNITS.get(name, "-")


@dataclass(frozen=True)
class Ittc57(ResistanceCurve):
    """Quick resistance estimate on the ITTC-1957 line [N].

    ``R(u) = 1/2 rho S u|u| ((1+k) C_F(Re) + C_R + C_A)``, ``Re = |u| L/nu``, with
    ``C_F = 0.075/(log10 Re - 2)**2`` ([ITTC57]; :func:`ittc57_friction_coefficient`,
    held at Re = 1e5 below it). Odd in u.

    Parameters
    ----------
    length : float
        Length on the waterline L [m], > 0 (the Reynolds length).
    wetted_surface : float
        Wetted surface S [m^2], > 0.
    form_factor : float, optional
        1+k [-], >= 1 (default 1.0: no form effect).
    residuary_coefficient : float, optional
        C_R [-], >= 0 (default 0), taken constant.
    correlation_allowance : float, optional
        C_A [-] (default 0); negative for large ships, as far as the total coefficient
        ``(1+k) C_F + C_R + C_A`` stays > 0 up to ``Re = 1e10`` (a 400 m ship at 25 m/s
        in sea water has 8.4e9). Beyond that Reynolds number a negative C_A can make R
        change sign.
    water_density : float, optional
        rho [kg/m^3], default 1025.
    kinematic_viscosity : float, optional
        nu [m^2/s], default 1.1883e-6 (sea water, 15 degC, [ITTC11]).
    """

    length: float | None = None
    wetted_surface: float | None = None
    form_factor: float = 1.0
    residuary_coefficient: float = 0.0
    correlation_allowance: float = 0.0
    water_density: float = SEA_WATER_DENSITY
    kinematic_viscosity: float = SEA_WATER_VISCOSITY

    def __post_init__(self):
        problems: list[str] = []
        spec = {"length": (True, 0.0, False), "wetted_surface": (True, 0.0, False),
                "form_factor": (False, 1.0, True),
                "residuary_coefficient": (False, 0.0, True),
                "correlation_allowance": (False, -math.inf, False),
                "water_density": (False, 0.0, False),
                "kinematic_viscosity": (False, 0.0, False)}
        for name, (required, bound, inclusive) in spec.items():
            unit = PARTICULAR_UNITS[name]
            x = _number(problems, name, getattr(self, name), unit, required=required)
            if x is None:
                continue
            if not (x >= bound if inclusive else x > bound):
                problems.append(f"{name} [{unit}] must be {'>=' if inclusive else '>'} "
                                f"{bound:g}, got {x!r}")
                continue
            object.__setattr__(self, name, x)
        if not problems:
            top = (self.form_factor * float(ittc57_friction_coefficient(_ITTC57_TOP_REYNOLDS))
                   + self.residuary_coefficient + self.correlation_allowance)
            if not top > 0:
                problems.append(
                    f"correlation_allowance [-] = {self.correlation_allowance!r} makes the "
                    f"total coefficient (1+k) C_F + C_R + C_A = {top:.6g} <= 0 at Re = "
                    f"{_ITTC57_TOP_REYNOLDS:g}: the resistance would push the ship; C_A of "
                    "large ships is a few 1e-4 below 0 at most")
        _raise(problems, "Ittc57", _init_names(self))

    @property
    def certified(self) -> bool:
        """True: :meth:`slope_bound` bounds ``|dR/du|`` in closed form."""
        return True

    @property
    def increasing(self) -> bool:
        """Whether R increases with speed by construction: when ``C_R + C_A >= 0``, as
        ``u**2 C_F(u)`` increases with u. A negative sum gives way to the falling C_F at
        some Reynolds number, so it is not claimed then."""
        return self.residuary_coefficient + self.correlation_allowance >= 0

    def slope_bound(self, u_a: float, u_b: float) -> float:
        """A bound ``L >= |dR/du|`` [N s/m] on ``[u_a, u_b]``:
        ``rho S u ((1+k) C_F + |C_R + C_A|)`` at the largest ``|u|``
        (``docs/holtrop.md``, "Certified lines").

        Parameters
        ----------
        u_a, u_b : float
            Interval ends [m/s], finite, ``u_a <= u_b``.

        Raises
        ------
        ParameterError
            For ends that are not finite or not in order, or speeds so large that the
            Reynolds number overflows.
        """
        low, high = _speed_span(u_a, u_b)
        scale = 0.5 * self.water_density * self.wetted_surface
        bound = _friction_slope(scale * self.form_factor, low, high, self.length,
                                self.kinematic_viscosity)
        # d/du (u^2 C) = 2 u C, of either sign for a negative C_A
        bound += 2.0 * scale * high * abs(self.residuary_coefficient
                                          + self.correlation_allowance)
        if not math.isfinite(bound):  # Re overflows for |u| near 1e308 m/s
            raise ParameterError(f"Ittc57: no finite bound on |dR/du| on [{u_a!r}, {u_b!r}] "
                                 "m/s")
        return bound * _BOUND_SAFETY

    def friction_coefficient(self, u):
        """C_F [-] at speeds ``u`` [m/s]."""
        re = np.abs(check_real("u", u)) * self.length / self.kinematic_viscosity
        return ittc57_friction_coefficient(re)

    def total_coefficient(self, u):
        """``(1+k) C_F + C_R + C_A`` [-] at speeds ``u`` [m/s]."""
        return (self.form_factor * self.friction_coefficient(u) + self.residuary_coefficient
                + self.correlation_allowance)

    def __call__(self, u):
        """Resistance R [N] at speeds ``u`` [m/s] (odd in u)."""
        u = check_finite("u", u)
        return 0.5 * self.water_density * self.wetted_surface * u * np.abs(u) \
            * self.total_coefficient(u)


def surge_added_mass(displacement, length, water_density=SEA_WATER_DENSITY) -> float:
    """Surge added mass by Söding's formula ``m_A = 2.7 rho V**(5/3) / L**2`` [kg].

    Parameters
    ----------
    displacement : float
        Displacement volume V [m^3], > 0.
    length : float
        Ship length L [m], > 0.
    water_density : float, optional
        rho [kg/m^3], default 1025.

    Returns
    -------
    float
        ``-X_udot`` [kg]; typically 5-10 % of the ship's mass for merchant hulls.

    Notes
    -----
    Söding (1982), "Prediction of ship steering capabilities", Schiffstechnik 29,
    pp. 3-29 ([S82]); the same formula is ``addedMassSurge.m`` of Fossen's Marine
    Systems Simulator (MSS), which takes V = m/rho. For the Holtrop-Mennen example
    hull (V = 37500 m^3, L = 205 m) it gives 2.767e6 kg, 7.2 % of rho V.
    """
    problems: list[str] = []
    v = _number(problems, "displacement", displacement, "m^3", required=True)
    n = _number(problems, "length", length, "m", required=True)
    r = _number(problems, "water_density", water_density, "kg/m^3", required=True)
    for name, x in (("displacement", v), ("length", n), ("water_density", r)):
        if x is not None and x <= 0:
            problems.append(f"{name} [{_unit(name)}] must be > 0, got {x!r}")
    _raise(problems, "surge_added_mass")
    added = 2.7 * r * v ** (5.0 / 3.0) / n ** 2
    # 2.7 (V^(1/3)/L)^2 of rho V: a few percent for a ship; a displacement in kg makes it
    # about 100 times that, a length in mm a millionth
    share = added / (r * v)
    if not SURGE_ADDED_MASS_SHARE[0] <= share <= SURGE_ADDED_MASS_SHARE[1]:
        problems.append(
            f"Söding's formula gives m_A = {added:.4g} kg, {share:.3g} times rho V, outside "
            f"[{SURGE_ADDED_MASS_SHARE[0]:g}, {SURGE_ADDED_MASS_SHARE[1]:g}] for any hull "
            f"(slenderness L/V^(1/3) = {n / v ** (1.0 / 3.0):.4g}): check that displacement "
            f"= {v!r} is in m^3 (not kg or t) and length = {n!r} in m (not mm)")
    _raise(problems, "surge_added_mass")
    return added


#: The range of ``m_A / (rho V)`` [-] that :func:`surge_added_mass` accepts: a
#: slenderness ``L / V^(1/3)`` from about 1.6 (a box) to about 52 (far beyond any ship).
SURGE_ADDED_MASS_SHARE = (1e-3, 1.0)
