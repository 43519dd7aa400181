"""Holtrop-Mennen, ITTC-1957 and surge added mass (fuzzyship.hull) against printed examples.

References
----------
[HM82] J. Holtrop and G. G. J. Mennen, "An approximate power prediction method",
       International Shipbuilding Progress 29(335), 1982, pp. 166-170; numerical example
       at the end of the paper (p. 170): the 205 m single-screw ship at 25 kn.
[H84]  J. Holtrop, "A statistical re-analysis of resistance and propulsion data",
       International Shipbuilding Progress 31(363), 1984, pp. 272-276; numerical example
       (p. 275): a 50 m twin-screw ship at 25-35 kn.

The printed digits were read from the papers as reproduced in public implementations
that test against them (sirehna/xdyn, ``HoltropMennenForceModelTest.cpp``;
enzoprt/gronflad, ``test_holtrop_mennen_1982.py``; ydeos/ydeos_hydrodynamics, its
own ``tests/test_holtrop_mennen.py``, whose comments give the printed m2, Fn_i, Fn_T and the
sign of c15). Where a fixture holds the computed value and notes the print (c15 and R_A
in xdyn and ydeos_hydrodynamics), the noted print is the one used here.
Where printed number and formula disagree, the formula is tested and the difference is
asserted and explained in ``docs/holtrop.md`` ("Printed numbers the formulas do not
reproduce"), the way ``tests/test_paper.py`` treats the Mielewczyk tables.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy import optimize
from scipy.integrate import solve_ivp

import fuzzyship as fs
from fuzzyship.errors import DomainWarning, ParameterError
from fuzzyship.hull import (
    HoltropMennen,
    HullParticularsWarning,
    Ittc57,
    ittc57_friction_coefficient,
    surge_added_mass,
)

KNOT = 1852.0 / 3600.0  # [m/s]

# -- [HM82] numerical example ------------------------------------------------------------

#: Inputs of the [HM82] example (L_wl 205 m; L_pp 200 m is not used by the method).
HM82_SHIP = dict(
    length=205.0, beam=32.0, draught_fore=10.0, draught_aft=10.0, displacement=37500.0,
    lcb=-0.75, midship_coefficient=0.98, waterplane_coefficient=0.75, bulb_area=20.0,
    bulb_centre=4.0, transom_area=16.0, appendage_area=50.0, appendage_factor=1.5,
    stern_coefficient=10.0,
)
HM82_SPEED = 25.0 * KNOT  # [m/s]

#: The printed results of [HM82] p. 170 (forces in kN), each with the absolute tolerance
#: of half a unit in its last printed digit.
HM82_PRINTED = {
    "froude": (0.2868, 5e-5),
    "C_P": (0.5833, 5e-5),
    "L_R": (81.385, 5e-4),  # [m]
    "i_E": (12.08, 5e-3),  # [deg]
    "c7": (0.1561, 5e-5),
    "c1": (1.398, 5e-4),
    "c3": (0.02119, 5e-6),
    "c2": (0.7595, 5e-5),
    "c5": (0.9592, 5e-5),
    "m1": (-2.1274, 5e-5),
    "c15": (1.69385, 5e-6),  # printed with a + sign
    "m2": (-0.17087, 5e-6),
    "lambda_": (0.6513, 5e-5),
    "P_B": (0.6261, 5e-5),
    "Fn_i": (1.5084, 5e-5),
    "Fn_T": (5.433, 5e-4),
    "C_A": (0.000352, 5e-7),
    "S": (7381.45, 5e-3),  # [m^2]
    "1+k1": (1.156, 5e-4),
    "C_F": (0.001390, 5e-7),
    "R_F": (869.63, 5e-3),
    "R_APP": (8.83, 5e-3),
    "R_W": (557.11, 5e-3),
    "R_B": (0.049, 5e-4),
    "R_TR": (0.0, 0.0),
    "R_A": (221.98, 5e-3),
    "R_total": (1793.26, 5e-3),
}

#: Printed numbers the formulas do not reproduce to their digits (docs/holtrop.md):
#: quantity -> (computed, what explains the print, reason). Asserted below: "sign" is
#: the print with the wrong sign, "hull+appendages" is C_A on S + S_APP reproducing it,
#: "near" is a gap below 7e-4 relative, its reason what is known of it.
HM82_DISAGREE = {
    "c15": (-1.69385, "sign", "sign typo: L^3/V = 229.7 < 512 gives -1.69385"),
    "m2": (-0.1709378, "near", "g = 9.81 or the printed C_P and Fn give -0.17087"),
    "Fn_i": (1.508517, "near", "not explained: 1.508347 with g = 9.81"),
    "R_F": (869.6396, "near", "input rounding: nu = 1.1882e-6 or u = 12.861 m/s gives 869.63"),
    "R_APP": (8.83607, "near", "printed 8.83 for 8.836 (truncated?): -6.8e-4 relative"),
    "R_W": (556.9525, "near", "the paper's rounded coefficients? see the test below"),
    "R_A": (220.5722, "hull+appendages", "printed R_A is C_A on S + S_APP (222.07), not S"),
    "R_total": (1792.0997, "hull+appendages", "follows R_W and R_A"),
}


def hm82(**changes):
    return HoltropMennen(**{**HM82_SHIP, "revision": "1982", **changes})


def hm82_values(curve: HoltropMennen) -> dict:
    c = curve.components(HM82_SPEED)
    coef = curve.coefficients
    out = {k: coef[k] for k in ("C_P", "L_R", "i_E", "c7", "c1", "c3", "c2", "c5", "m1",
                                "c15", "lambda_", "P_B", "C_A", "S", "1+k1")}
    out.update(froude=float(c.froude), C_F=float(c.friction_coefficient),
               R_F=float(c.frictional) / 1e3, R_APP=float(c.appendage) / 1e3,
               R_W=float(c.wave) / 1e3, R_B=float(c.bulb) / 1e3, R_TR=float(c.transom) / 1e3,
               R_A=float(c.correlation) / 1e3, R_total=float(c.total) / 1e3,
               Fn_T=HM82_SPEED / coef["transom_speed"])
    # the code keeps m2 and Fn_i internal: recover the ones its R_W and R_B used
    fn, rho_g = out["froude"], curve.water_density * curve.gravity
    scale = coef["c1"] * coef["c2"] * coef["c5"] * curve.displacement * rho_g
    out["m2"] = ((math.log(float(c.wave) / scale) - coef["m1"] * fn ** coef["d"])
                 / math.cos(coef["lambda_"] * fn ** -2))
    bulb = float(c.bulb) / (0.11 * math.exp(-3 * coef["P_B"] ** -2)
                            * curve.bulb_area ** 1.5 * rho_g)  # Fn_i^3/(1 + Fn_i^2)
    out["Fn_i"] = optimize.brentq(lambda x: x**3 / (1 + x**2) - bulb, 0.0, 10.0,
                                  xtol=1e-15)
    return out


@pytest.mark.parametrize("quantity", list(HM82_PRINTED))
def test_hm82_example_component_by_component(quantity):
    """[HM82] p. 170, revision '1982': every printed digit, or a listed disagreement."""
    printed, tol = HM82_PRINTED[quantity]
    hull = hm82_values(hm82())[quantity]
    if quantity not in HM82_DISAGREE:
        assert hull == pytest.approx(printed, abs=tol * (1 + 1e-9)), quantity
        return
    computed, explained, reason = HM82_DISAGREE[quantity]
    assert abs(hull - printed) > tol, f"{quantity} now reproduces: drop it from the list"
    assert hull == pytest.approx(computed, rel=1e-6), reason
    if explained == "sign":  # the digits agree, the sign does not
        assert -hull == pytest.approx(printed, abs=tol * (1 + 1e-9)), reason
    elif explained == "hull+appendages":  # reproduces the printed figure to 4e-4
        both = hm82_values(hm82(correlation_surface="hull+appendages"))[quantity]
        assert both == pytest.approx(printed, rel=4e-4), reason
    else:
        assert hull == pytest.approx(printed, rel=7e-4), reason


def test_hm82_printed_total_is_the_sum_of_the_printed_components():
    p = {k: v for k, (v, _) in HM82_PRINTED.items()}
    total = p["1+k1"] * p["R_F"] + p["R_APP"] + p["R_W"] + p["R_B"] + p["R_TR"] + p["R_A"]
    assert total == pytest.approx(p["R_total"], abs=0.01)


def hm82_wave(c1, c2, c5, m1, m2, lam, fn, g=9.80665):
    """[HM82] R_W [kN] of the example ship, written out from its coefficients."""
    return (c1 * c2 * c5 * 37500 * 1025 * g
            * math.exp(m1 * fn**-0.9 + m2 * math.cos(lam * fn**-2)) / 1e3)


def test_hm82_wave_resistance_with_the_printed_rounded_coefficients():
    """R_W is the formula; the paper's rounded coefficients are a hypothesis for its
    557.11 kN: rounding c1, c2, c5, m1 closes 91 % of the gap, rounding m2 and lambda
    as well closes it (docs/holtrop.md)."""
    hull = hm82()
    coef, fn = hull.coefficients, hm82_values(hull)["froude"]
    m2 = coef["c15"] * coef["C_P"] ** 2 * math.exp(-0.1 * fn**-2)
    exact = hm82_wave(coef["c1"], coef["c2"], coef["c5"], coef["m1"], m2, coef["lambda_"],
                      fn)
    assert hm82_values(hull)["R_W"] == pytest.approx(exact, rel=1e-13)
    four = hm82_wave(1.398, 0.7595, 0.9592, -2.1274, m2, coef["lambda_"], fn)
    assert four == pytest.approx(557.09569, abs=5e-6)  # 0.014 kN short of the print
    six = hm82_wave(1.398, 0.7595, 0.9592, -2.1274, -0.17087, 0.6513, fn)
    assert six == pytest.approx(557.11356, abs=5e-6)  # rounds to the printed 557.11
    # Fn unrounded: the printed 0.2868 moves R_W by -0.25 kN
    assert hm82_wave(1.398, 0.7595, 0.9592, -2.1274, -0.17087, 0.6513, 0.2868) \
        == pytest.approx(556.85947, abs=5e-6)


def test_hm82_which_gravity():
    """The printed m2, Fn_i and Fn_T do not agree on g (docs/holtrop.md)."""
    std, g981 = hm82_values(hm82()), hm82_values(hm82(gravity=9.81))
    assert g981["m2"] == pytest.approx(-0.17087, abs=5e-6)  # 9.81 fits m2
    assert std["Fn_T"] == pytest.approx(5.433, abs=5e-4)  # 9.80665 fits Fn_T
    assert g981["Fn_T"] == pytest.approx(5.43204, abs=5e-6)  # 9.81 does not
    assert std["Fn_i"] == pytest.approx(1.508517, abs=5e-7)  # neither fits Fn_i 1.5084
    assert g981["Fn_i"] == pytest.approx(1.508347, abs=5e-7)
    # m2 also fits the printed, rounded C_P and Fn, whatever g
    assert -1.69385 * 0.5833**2 * math.exp(-0.1 * 0.2868**-2) == pytest.approx(
        -0.17087, abs=5e-6)


def test_hm82_example_with_the_1984_revision():
    """The 1984 form factor and m4 on the 1982 ship: hand-computed (docs/holtrop.md)."""
    c = HoltropMennen(**HM82_SHIP).components(HM82_SPEED)
    assert float(c.form_factor) == pytest.approx(1.185081, rel=1e-6)
    assert float(c.wave) / 1e3 == pytest.approx(554.029, rel=2e-6)
    assert float(c.total) / 1e3 == pytest.approx(1814.080, rel=2e-6)
    # the rest is the 1982 method in both revisions
    old = hm82().components(HM82_SPEED)
    for name in ("frictional", "appendage", "bulb", "transom", "correlation"):
        assert float(getattr(c, name)) == float(getattr(old, name)), name


# -- [H84] numerical example -------------------------------------------------------------

H84_SHIP = dict(
    length=50.0, beam=12.0, draught_fore=3.1, draught_aft=3.3, displacement=900.0, lcb=-4.5,
    midship_coefficient=0.78, waterplane_coefficient=0.80, transom_area=10.0,
    appendage_area=50.0, appendage_factor=3.0, wetted_surface=584.9, half_entrance_angle=25.0,
)
#: [H84] p. 275: speed [kn] -> R_W, R_APP, R_TR, R [kN], printed to the kN.
H84_PRINTED = {
    25: (475, 21, 25, 662), 27: (512, 24, 16, 715), 29: (539, 28, 2, 756),
    31: (564, 31, 0, 807), 33: (590, 35, 0, 864), 35: (618, 39, 0, 925),
}
H84_COEFFICIENTS = {"1+k1": 1.297, "c17": 1.4133, "m3": -2.0298, "c5": 0.7329,
                    "lambda_": 0.7440, "L_R": 14.1728, "C_A": 0.00064, "C_P": 0.60096}


def test_h84_coefficients():
    coef = HoltropMennen(**H84_SHIP).coefficients
    for name, printed in H84_COEFFICIENTS.items():
        digits = len(repr(printed).split(".")[1])
        assert coef[name] == pytest.approx(printed, abs=0.5 * 10**-digits), name


@pytest.mark.parametrize("knots", list(H84_PRINTED))
def test_h84_example_high_speed_branch(knots):
    """[H84] p. 275: every speed lies on the Fn > 0.55 formula (c17, m3)."""
    rw, rapp, rtr, total = H84_PRINTED[knots]
    with pytest.warns(HullParticularsWarning, match=r"Froude number Fn = 0\.[5-8]\d+"):
        c = HoltropMennen(**H84_SHIP).components(knots * KNOT)
    with pytest.warns(HullParticularsWarning):
        both = HoltropMennen(**H84_SHIP, correlation_surface="hull+appendages").components(
            knots * KNOT)
    assert float(c.froude) > 0.55
    assert float(c.wave) / 1e3 == pytest.approx(rw, abs=0.5)
    assert float(c.appendage) / 1e3 == pytest.approx(rapp, abs=0.5)
    if knots == 27:  # printed 16 kN; c6 = 0.2 (1 - 0.2 Fn_T) gives 15.445 (docs/holtrop.md)
        assert float(c.transom) / 1e3 == pytest.approx(15.445, abs=1e-3)
    else:
        assert float(c.transom) / 1e3 == pytest.approx(rtr, abs=0.5)
    # the printed totals take C_A on S + S_APP; on S alone they are 2.7-5.3 kN lower
    assert float(both.total) / 1e3 == pytest.approx(total, abs=0.5)
    assert 2.5 < total - float(c.total) / 1e3 < 5.5


# -- properties of the curve -------------------------------------------------------------


@pytest.fixture(scope="module")
def ship():
    return HoltropMennen(**HM82_SHIP)


def test_zero_odd_increasing_and_sum(ship):
    u = np.linspace(0.0, 13.0, 2601)
    r = ship(u)
    assert ship(0.0) == 0.0
    assert np.all(np.diff(r) > 0)
    np.testing.assert_array_equal(ship(-u), -r)
    c = ship.components(np.concatenate([-u, u]))
    parts = (c.viscous + c.appendage + c.wave + c.bulb + c.transom + c.correlation)
    np.testing.assert_allclose(parts, c.total, rtol=1e-15, atol=0)
    assert c.total.shape == (2 * len(u),)
    assert np.all(np.isfinite(ship(np.array([1e-300, 1e-9, 1e-3]))))


def test_curve_has_concave_stretches_and_kinks(ship):
    """The wave hump makes R concave above 12.48 m/s (1984; 1982: 9.30-9.41 and
    11.64-12.96 m/s); the transom term's kink at Fn_T = 5 is convex (docs/holtrop.md)."""
    u = np.linspace(0.5, 13.0, 25001)
    d2 = np.diff(ship(u), 2)
    concave = u[1:-1][d2 < 0]
    assert concave.min() == pytest.approx(12.484, abs=1e-3) and concave.max() > 12.999
    transom_kink = 5 * ship.coefficients["transom_speed"]
    assert transom_kink == pytest.approx(11.836173, rel=1e-6)
    assert transom_kink in ship.kink_speeds
    left, right = (ship.derivative(transom_kink + s * 1e-3) for s in (-1.0, 1.0))
    assert right > left  # the transom drag ends with a negative slope


def test_derivative_matches_differences(ship):
    u = np.array([2.0, 6.0, 10.0, 12.5])
    h = 1e-4
    np.testing.assert_allclose(ship.derivative(u), (ship(u + h) - ship(u - h)) / (2 * h),
                               rtol=1e-6)


def test_froude_limit_warnings(ship):
    fast = 0.5 * math.sqrt(9.80665 * 205.0)  # Fn = 0.5
    with pytest.warns(HullParticularsWarning, match=r"Froude number Fn = 0\.5 .*\[0, 0\.45\]"):
        ship.components([1.0, fast])
    with pytest.warns(HullParticularsWarning, match=r"speeds above 20\.1767 m/s .*Fn > 0\.45"):
        ship(np.array([fast]))
    with warnings.catch_warnings():
        warnings.simplefilter("error", HullParticularsWarning)
        ship(np.linspace(0, 13, 11))
        ship.components(13.0)


@pytest.mark.parametrize("change, pattern", [
    (dict(displacement=56000.0, waterplane_coefficient=0.9),
     r"prismatic coefficient C_P = 0\.8\d+ .*\[0\.55, 0\.85\]"),
    (dict(length=330.0, displacement=60000.0),
     r"length-beam ratio L/B = 10\.3\d* .*\[3\.9, 9\.5\]"),
    (dict(draught_fore=7.0, draught_aft=7.0, displacement=26250.0),
     r"beam-draught ratio B/T = 4\.57\d* .*\[2\.1, 4\]"),
])
def test_particulars_outside_the_range_warn(change, pattern):
    with pytest.warns(HullParticularsWarning, match=pattern):
        HoltropMennen(**{**HM82_SHIP, **change})


def test_unit_slips_and_impossible_particulars_are_named():
    # a naval architect's review: draughts in mm gave only "C_P must be in (0.25, 1)",
    # a stern coefficient of 1000 and a waterplane smaller than the block passed
    for change in (dict(draught_fore=10000.0, draught_aft=10000.0), dict(length=205000.0),
                   dict(beam=32000.0)):
        with pytest.raises(ParameterError, match=r"C_B = 0\.000571646; check displacement "
                           r"\[m\^3\], the dimensions and C_M \(.*a dimension in mm makes C_B "
                           r"about 1000 times too small"):
            HoltropMennen(**{**HM82_SHIP, **change})
    with pytest.raises(ParameterError, match=r"displacement in kg about 1000 times too large"):
        HoltropMennen(**{**HM82_SHIP, "displacement": 37500.0 * 1025})
    with pytest.raises(ParameterError, match=r"stern_coefficient C_stern \[-\] must be in "
                       r"\[-25, 10\] .* got 1000\.0"):
        HoltropMennen(**{**HM82_SHIP, "stern_coefficient": 1000})
    with pytest.warns(HullParticularsWarning, match=r"C_WP = 0\.5 is below the block "
                      r"coefficient C_B = 0\.571646"):
        HoltropMennen(**{**HM82_SHIP, "waterplane_coefficient": 0.5})
    # Söding's added mass: 7.2 % of rho V for the example hull, refused for a
    # displacement in kg (7.3 times rho V) or a length in mm (7e-8 times)
    assert surge_added_mass(37500.0, 205.0) == pytest.approx(2.767e6, rel=1e-3)
    for args, share in (((37500.0 * 1025, 205.0), "7.32 times"),
                        ((37500.0, 205000.0), "7.2e-08 times")):
        with pytest.raises(ParameterError, match=rf"m_A = .* kg, {share} rho V, outside "
                           r"\[0\.001, 1\] .* check that displacement"):
            surge_added_mass(*args)


def test_the_froude_warning_is_shown_once_per_hull_not_per_length():
    # its text named L alone, so a second hull of the same length was silent
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default", HullParticularsWarning)
        for beam in (32.0, 30.0):
            HoltropMennen(**{**HM82_SHIP, "beam": beam})(np.array([5.0, 22.0]))
    froude = [w for w in caught if "Froude number" in str(w.message)]
    assert len(froude) == 2, [str(w.message) for w in caught]


def test_inside_the_range_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error", HullParticularsWarning)
        HoltropMennen(**HM82_SHIP)
        hm82()


def test_missing_inputs_reported_together():
    with pytest.raises(ParameterError, match=r"8 invalid input\(s\)") as err:
        HoltropMennen()
    for name in ("length [m]", "beam [m]", "draught_fore [m]", "draught_aft [m]",
                 "displacement [m^3]", "lcb [% of L]", "midship_coefficient [-]",
                 "waterplane_coefficient [-]"):
        assert f"{name} is required but missing" in str(err.value)


def test_bad_inputs_reported_together():
    bad = {**HM82_SHIP, "length": -205.0, "midship_coefficient": 1.2,
           "waterplane_coefficient": 0.0, "bulb_area": -1.0, "appendage_factor": 0.5,
           "revision": "1999", "beam": "wide"}
    with pytest.raises(ParameterError, match=r"7 invalid input\(s\)") as err:
        HoltropMennen(**bad)
    text = str(err.value)
    assert "length [m] must be > 0, got -205.0" in text
    assert "midship_coefficient [-] must be in (0, 1], got 1.2" in text
    assert "waterplane_coefficient [-] must be in (0, 1], got 0.0" in text
    assert "bulb_area [m^2] must be >= 0, got -1.0" in text
    assert "appendage_factor 1+k2 [-] must be >= 1, got 0.5" in text
    assert "revision must be '1982' or '1984', got '1999'" in text
    assert "beam [m] must be a real number, got 'wide'" in text
    # each is about one argument, so that a config can name its key
    assert [name for name, _ in err.value.arguments] == [
        "beam", "length", "bulb_area", "midship_coefficient", "waterplane_coefficient",
        "appendage_factor", "revision"]
    with pytest.raises(ParameterError) as err:  # a relation names no one argument
        HoltropMennen(**{**HM82_SHIP, "length": 205000.0})
    assert [name for name, _ in err.value.arguments] == [None]


@pytest.mark.parametrize("change, pattern", [
    (dict(bulb_centre=None), r"bulb_centre h_B \[m\] is required when bulb_area > 0"),
    (dict(appendage_factor=None), r"appendage_factor 1\+k2 \[-\] is required"),
    (dict(bulb_centre=9.5), r"bulb_centre h_B \[m\] = 9\.5 must be below"),
    (dict(transom_area=320.0), r"transom_area A_T \[m\^2\] = 320\.0 must be smaller than"),
    (dict(displacement=80000.0), r"block coefficient C_B .* = 1\.21\d* must be in \(0, 1\]"),
    (dict(half_entrance_angle=95.0), r"half_entrance_angle \[deg\] must be in \(0, 90\)"),
    (dict(wetted_surface=0.0), r"wetted_surface \[m\^2\] must be > 0, got 0\.0"),
    (dict(correlation_surface="wet"), r"correlation_surface must be 'hull' or"),
    (dict(draught_aft=math.nan), r"draught_aft \[m\] must be finite, got nan"),
])
def test_each_bad_input_is_named(change, pattern):
    with pytest.raises(ParameterError, match=pattern):
        HoltropMennen(**{**HM82_SHIP, **change})


def test_tabulate(ship):
    tab = ship.tabulate((0.0, 13.0), 27)
    assert isinstance(tab, fs.TabulatedResistance)
    assert tab.domain == (0.0, 13.0)
    assert np.any(np.isclose(tab.speed, 5 * ship.coefficients["transom_speed"], rtol=0,
                             atol=1e-12))
    np.testing.assert_allclose(tab(tab.speed), ship(tab.speed), rtol=1e-15)
    u = np.linspace(0.0, 13.0, 5001)
    fine = ship.tabulate((0.0, 13.0), 131)
    assert np.max(np.abs(fine(u) - ship(u))) < 150.0  # [N], of 1.5e6 N (docs/holtrop.md)
    with pytest.raises(ParameterError, match="n must be an integer >= 3"):
        ship.tabulate((0.0, 13.0), 2)
    with pytest.raises(ParameterError, match="low < high"):
        ship.tabulate((13.0, 0.0))
    with pytest.warns(HullParticularsWarning, match="Fn = 0.5"):
        ship.tabulate((0.0, 0.5 * math.sqrt(9.80665 * 205.0)), 5)


# -- ITTC-1957 quick estimate ------------------------------------------------------------


def test_ittc57_hand_computed():
    """L 100 m, S 2000 m^2, 5 m/s: Re = 4.207692e8, log10 Re - 2 = 6.624044,
    C_F = 0.075/43.87796 = 1.709286e-3; R = 0.5*1025*2000*25 C_tot = 25.625e6 C_tot."""
    curve = Ittc57(length=100.0, wetted_surface=2000.0)
    assert float(curve.friction_coefficient(5.0)) == pytest.approx(1.709286e-3, rel=1e-6)
    assert float(curve(5.0)) == pytest.approx(43800.47, rel=1e-6)
    full = Ittc57(length=100.0, wetted_surface=2000.0, form_factor=1.2,
                  residuary_coefficient=5e-4, correlation_allowance=2e-4)
    # (1.2*1.709286e-3 + 7e-4) * 25.625e6 = 70498.06 N
    assert float(full(5.0)) == pytest.approx(70498.06, rel=1e-6)
    assert float(full(-5.0)) == -float(full(5.0))
    assert float(full(0.0)) == 0.0
    u = np.linspace(0.0, 10.0, 1001)
    assert np.all(np.diff(full(u)) > 0)


def test_ittc57_line_and_its_low_reynolds_hold():
    assert float(ittc57_friction_coefficient(1e9)) == pytest.approx(0.075 / 49, rel=1e-15)
    assert float(ittc57_friction_coefficient(100.0)) == float(ittc57_friction_coefficient(1e5))
    assert float(ittc57_friction_coefficient(1e5)) == pytest.approx(0.075 / 9, rel=1e-15)


def test_ittc57_bad_inputs():
    with pytest.raises(ParameterError, match=r"3 invalid input\(s\)") as err:
        Ittc57(length=-1.0, form_factor=0.9)
    text = str(err.value)
    assert "length [m] must be > 0, got -1.0" in text
    assert "wetted_surface [m^2] is required but missing" in text
    assert "form_factor [-] must be >= 1, got 0.9" in text


# -- surge added mass --------------------------------------------------------------------


def test_surge_added_mass_soding():
    """2.7 * 1025 * 37500**(5/3) / 205**2: 37500**(5/3) = 4.201317e7 -> 2.766721e6 kg."""
    m_a = surge_added_mass(37500.0, 205.0)
    assert m_a == pytest.approx(2.766721e6, rel=1e-6)
    assert 0.05 < m_a / (1025.0 * 37500.0) < 0.10
    assert surge_added_mass(900.0, 50.0, water_density=1000.0) == pytest.approx(
        2.7 * 1000.0 * 900.0 ** (5 / 3) / 2500.0, rel=1e-15)
    with pytest.raises(ParameterError, match=r"2 invalid input\(s\)"):
        surge_added_mass(-1.0, 0.0)


# -- the curve in the Takagi-Sugeno model ------------------------------------------------

REGIMES = [fs.Regime("manoeuvring", fs.Membership("trapmf", (0.0, 0.0, 4.0, 7.0))),
           fs.Regime("sea", fs.Membership("trapmf", (4.0, 7.0, 13.0, 13.0)))]


@pytest.fixture(scope="module", params=["holtrop", "table"])
def surge_model(request, ship):
    curve = ship if request.param == "holtrop" else ship.tabulate((0.0, 13.0), 131)
    model = fs.SurgeModel(mass=ship.mass, added_mass=surge_added_mass(37500.0, 205.0),
                          curve=curve, speed_range=(0.0, 13.0), tolerance=0.1,
                          regimes=REGIMES, name=request.param)
    return model


def test_resistance_bounds_enclose_the_curve(surge_model):
    u = np.linspace(0.0, 13.0, 40001)
    r = surge_model.curve(u)
    lower, upper = surge_model.resistance_bounds(u)
    tol = 1e-9 * float(r[-1])  # rounding of the blend and of the polished line search
    assert np.all(lower <= r + tol), f"min(R - lower) = {np.min(r - lower)!r} N"
    assert np.all(r <= upper + tol), f"min(upper - R) = {np.min(upper - r)!r} N"
    assert surge_model.worst_band <= 0.1 * (1 + 1e-12)


def test_simulated_bounds_enclose_the_exact_speed(surge_model):
    """Accelerate from rest and slow down from 13 m/s to the speed of R = T, 12.6 m/s,
    across the transom kink (11.84 m/s) and the concave stretch above 12.5 m/s."""
    curve = surge_model.curve
    thrust = float(curve(12.6))
    m = surge_model.mass + surge_model.added_mass
    t = np.linspace(0.0, 3000.0, 301)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DomainWarning)
        res = surge_model.simulate(thrust, t, np.array([0.0, 13.0]))
    assert res.ok
    for k, u0 in enumerate((0.0, 13.0)):
        sol = solve_ivp(lambda s, y: [(thrust - float(curve(min(max(y[0], 0.0), 13.0)))) / m],
                        (0.0, 3000.0), [u0], method="DOP853", rtol=1e-10, atol=1e-12,
                        t_eval=t)
        assert sol.success
        exact = sol.y[0]
        assert np.all(res.lower[k] <= exact + 1e-7), np.min(exact - res.lower[k])
        assert np.all(exact <= res.upper[k] + 1e-7), np.min(res.upper[k] - exact)
        assert abs(exact[-1] - 12.6) < 0.05
        assert np.max(res.upper[k] - res.lower[k]) <= res.band[-1] + 1e-6


# -- certified lines: the closed-form bound on |dR/du| (docs/holtrop.md) ----------------

def _largest_quotient(curve, u_a, u_b, n=200_001):
    """max |R(u') - R(u)|/(u' - u) over neighbouring speeds: by the mean value theorem
    no larger than sup |R'| on [u_a, u_b], so any true bound L must exceed it."""
    u = np.linspace(u_a, u_b, n)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HullParticularsWarning)
        r = curve(u)
    return float(np.max(np.abs(np.diff(r)) / np.diff(u)))


HULLS = {
    "HM82 ship, 1984": lambda: HoltropMennen(**HM82_SHIP),
    "HM82 ship, 1982": lambda: hm82(),
    "HM82 ship, bare hull": lambda: HoltropMennen(**{
        **HM82_SHIP, "bulb_area": 0.0, "bulb_centre": None, "transom_area": 0.0,
        "appendage_area": 0.0, "appendage_factor": None}),
    "H84 ship (Fn to 0.8)": lambda: HoltropMennen(**H84_SHIP),
    "H84 ship, 1982": lambda: HoltropMennen(**H84_SHIP, revision="1982"),
}


@pytest.mark.parametrize("hull", list(HULLS))
def test_the_slope_bound_holds_and_is_not_vacuous(hull):
    curve = HULLS[hull]()
    root = math.sqrt(curve.gravity * curve.length)
    kinks = [k for k in curve.kink_speeds if k < 0.9 * root]
    intervals = [(0.0, 0.65 * root), (0.0, 1e-3), (0.0, 0.05 * root), (-3.0, 2.0),
                 (0.3 * root, 0.45 * root), (0.38 * root, 0.6 * root),
                 (0.5 * root, 0.9 * root)]
    intervals += [(0.9 * k, 1.1 * k) for k in kinks]  # across every kink
    for u_a, u_b in intervals:
        bound = curve.slope_bound(u_a, u_b)
        quotient = _largest_quotient(curve, u_a, u_b)
        assert bound >= quotient, (hull, u_a, u_b, bound, quotient)
        # a bound many times the slope would certify nothing within the search's budget
        assert bound <= 10.0 * quotient, (hull, u_a, u_b, bound, quotient)


def test_ittc57_slope_bound_and_monotonicity():
    curve = Ittc57(length=100.0, wetted_surface=2000.0, form_factor=1.2,
                   residuary_coefficient=5e-4, correlation_allowance=2e-4)
    assert curve.certified and curve.increasing
    for u_a, u_b in [(0.0, 12.0), (-4.0, 1.0), (0.0, 1e-4), (5.0, 6.0)]:
        bound = curve.slope_bound(u_a, u_b)
        quotient = _largest_quotient(curve, u_a, u_b)
        assert quotient <= bound <= 2.5 * quotient, (u_a, u_b, bound, quotient)
    assert np.all(np.diff(curve(np.linspace(-12.0, 12.0, 20001))) > 0.0)


def test_hull_models_are_certified_and_their_results_rigorous():
    model = fs.load_model("configs/holtrop_example.yaml")
    assert model.certified
    thrust = float(model.curve(12.6))
    t = np.linspace(0.0, 3000.0, 301)
    res = model.simulate(thrust, t, np.array([0.0, 13.0]), reference=True)
    assert res.ok and res.rigorous, res.rigour
    # the reference is solve_ivp at rtol 1e-10: its own error is the only slack
    assert np.all(res.lower <= res.reference + 1e-8), np.min(res.reference - res.lower)
    assert np.all(res.reference <= res.upper + 1e-8), np.min(res.upper - res.reference)


def test_a_wrong_hull_bound_would_be_caught_while_the_model_is_built(monkeypatch):
    """The line search refuses a bound that two of its samples disprove, so a hull's
    bound too small by half is caught when a model is built on it (a bound wrong by
    less than the samples can show would not be)."""
    halved = HoltropMennen.slope_bound
    monkeypatch.setattr(HoltropMennen, "slope_bound",
                        lambda self, u_a, u_b: 0.5 * halved(self, u_a, u_b))
    hull = HoltropMennen(**HM82_SHIP)
    with pytest.raises(ParameterError, match="is not a bound on"):
        fs.SurgeModel(mass=hull.mass, curve=hull, speed_range=(0.0, 13.0), tolerance=0.1,
                      regimes=REGIMES)


def test_the_slope_bound_is_finite_at_the_tiniest_speeds():
    # a hostile review: f**-p overflowed a Python float below u = 1e-71 m/s
    for curve in (HoltropMennen(**HM82_SHIP), hm82()):
        c, rho = curve.coefficients, curve.water_density
        cf = float(ittc57_friction_coefficient(0.0))  # held at Re = 1e5
        # near rest the wave and bulb terms vanish; the friction-like terms give
        # L/u -> rho (S (1+k1) + S_APP (1+k2)) C_F + rho S |C_A|, the transom 0.2 rho A_T
        limit = rho * ((c["S"] * c["1+k1"] + curve.appendage_area * curve.appendage_factor)
                       * cf + c["correlation_area"] * abs(c["C_A"])
                       + 0.2 * curve.transom_area)
        for top in (1e-5, 1e-80, 1e-200, 1e-300):  # below Re = 1e5
            bound = curve.slope_bound(0.0, top)
            assert bound / top == pytest.approx(limit, rel=1e-3), (top, bound / top, limit)
        assert curve.slope_bound(0.0, 1e-3) >= _largest_quotient(curve, 0.0, 1e-3, 1001)


def test_a_waterplane_coefficient_of_one_asks_for_the_entrance_angle():
    # C_WP = 1 makes Holtrop's i_E estimate exactly 90 deg, and c1 divides by 90 - i_E
    ship = dict(length=127.8, beam=56.29, draught_fore=10.66, draught_aft=10.07,
                displacement=59133.2, lcb=0.28, midship_coefficient=0.9224,
                waterplane_coefficient=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HullParticularsWarning)
        with pytest.raises(ParameterError, match=r"i_E = 90 deg.*give half_entrance_angle"):
            HoltropMennen(**ship)
        assert HoltropMennen(**ship, half_entrance_angle=30.0).slope_bound(0.0, 5.0) > 0


def test_ittc57_under_a_current_interval_is_proved_and_encloses_its_members():
    # Ittc57 increases by construction, so the worst case at the current's ends is
    # proved (docs/uncertainty.md), not seen at samples
    curve = Ittc57(length=100.0, wetted_surface=2000.0, form_factor=1.2,
                   residuary_coefficient=5e-4, correlation_allowance=2e-4)
    mass = 5e6
    model = fs.SurgeModel(
        mass=mass, curve=curve, speed_range=(-2.0, 10.0), tolerance=0.1,
        regimes=[fs.Regime("all", fs.Membership("trapmf", (-2.0, -2.0, 10.0, 10.0)))],
        uncertainty=fs.Uncertainty(current=(-0.3, 0.3)))
    thrust = float(curve(6.0))
    t = np.linspace(0.0, 600.0, 61)
    u0 = np.array([2.0, 7.0])
    res = model.simulate(thrust, t, u0)
    assert res.ok and res.rigorous, res.rigour
    for current in (lambda s: -0.3, lambda s: 0.3, lambda s: 0.3 * math.sin(s / 20.0)):
        for k, start in enumerate(u0):
            exact = solve_ivp(lambda s, y, c=current: [(thrust - float(curve(y[0] - c(s))))
                                                       / mass],
                              (0.0, 600.0), [start], method="DOP853", rtol=1e-11,
                              atol=1e-12, t_eval=t, max_step=2.0).y[0]
            assert np.all(res.lower[k] <= exact + 1e-9), np.min(exact - res.lower[k])
            assert np.all(exact <= res.upper[k] + 1e-9), np.min(res.upper[k] - exact)


def _holtrop_yaml(tmp_path, **changes):
    particulars = {**{k: v for k, v in HM82_SHIP.items()}, **changes}
    lines = ["name: a hull", "resistance:", "  law: holtrop"]
    lines += [f"  {k}: {v}" for k, v in particulars.items()]
    lines += ["speed_range: [0.0, 13.0]", "tolerance: 0.1", "regimes:", "  - name: all",
              "    membership: {shape: trapmf, params: [0.0, 0.0, 13.0, 13.0]}"]
    path = tmp_path / "hull.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_a_yaml_revision_may_be_a_number_and_a_unit_hint_names_the_particular_s_unit(tmp_path):
    # a new user's review: `revision: 1982` (YAML reads an int) was refused as "must be
    # '1982' or '1984', got 1982"; "32 m" was told to declare the unit under units:
    model = fs.load_model(_holtrop_yaml(tmp_path, revision=1982))
    assert model.curve.revision == "1982" and model.curve == hm82()
    with pytest.raises(fs.ConfigError, match=r"key 'resistance.beam'.*this hull particular "
                       r"is in m whatever 'units:' says: write 32"):
        fs.load_model(_holtrop_yaml(tmp_path, beam='"32 m"', revision='"1982"'))
    with pytest.raises(fs.ConfigError, match=r"key 'resistance.half_entrance_angle'.*is in "
                       r"deg whatever 'units:' says: write 25"):
        fs.load_model(_holtrop_yaml(tmp_path, half_entrance_angle='"25 deg"'))
    with pytest.raises(fs.ConfigError, match=r"key 'resistance.length'.*is in m whatever "
                       r"'units:' says: write its value in m"):
        fs.load_model(_holtrop_yaml(tmp_path, length='"672 ft"'))
    assert fs.load_model(_holtrop_yaml(tmp_path, revision=1984.0)).curve.revision == "1984"


def test_a_nan_speed_is_refused_not_returned_as_a_nan_force():
    for curve in (HoltropMennen(**HM82_SHIP), Ittc57(length=100.0, wetted_surface=2000.0)):
        with pytest.raises(ParameterError, match="u must be finite"):
            curve(np.array([1.0, np.nan]))


def test_the_froude_warning_is_shown_once_while_a_model_is_built():
    # a new user's review: building a model past Fn = 0.45 showed it six times, once per
    # line of the library that evaluates R
    hull = HoltropMennen(**HM82_SHIP)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default", HullParticularsWarning)
        fs.SurgeModel(mass=hull.mass, curve=hull, speed_range=(0.0, 22.0), tolerance=0.2,
                      regimes=[fs.Regime("all", fs.Membership("trapmf", (0, 0, 22, 22)))])
    shown = [w for w in caught if "speeds above" in str(w.message)]
    assert len(shown) == 1
    # it names the user's line, not the library's, so filters by module still work
    assert shown[0].filename == __file__
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default", HullParticularsWarning)
        warnings.filterwarnings("ignore", category=HullParticularsWarning, module=__name__)
        HoltropMennen(**HM82_SHIP)(np.array([21.0]))
    assert not [w for w in caught if "speeds above" in str(w.message)]


def test_a_mass_far_from_the_hulls_displacement_is_asked_about(tmp_path):
    # a new user's review: with law: holtrop a mass in tonnes written as kg (1000 times
    # below rho V) got only hints about the mass and resistance in general, and an ITTC
    # coefficient off by 1000 was blamed on the mass
    from fuzzyship.config import unit_questions

    hull = HoltropMennen(**HM82_SHIP)
    regimes = [fs.Regime("all", fs.Membership("trapmf", (0.0, 0.0, 13.0, 13.0)))]

    def questions(curve, mass):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model = fs.SurgeModel(mass=mass, curve=curve, speed_range=(0.0, 13.0),
                                  tolerance=0.2, regimes=regimes)
        return " | ".join(unit_questions(model))

    assert questions(hull, hull.mass) == ""
    assert questions(hull, 0.81 * hull.mass) == questions(hull, 1.24 * hull.mass) == ""
    assert "displacement mass" in questions(hull, 0.79 * hull.mass)
    assert "displacement mass" in questions(hull, 1.26 * hull.mass)
    # the mass is the hull's, the resistance absurd: only the particulars are asked about
    heavy = HoltropMennen(**{**HM82_SHIP, "wetted_surface": 7.4e6})  # S in dm^2
    text = questions(heavy, heavy.mass)
    assert "is it a hull particular in the wrong unit" in text and "tonnes" not in text
    text = questions(hull, hull.mass / 1000)
    assert "0.001 times the hull's displacement mass rho V" in text
    assert "a mass in tonnes given as kg" in text
    assert "2 times the hull's displacement mass" in questions(hull, 2 * hull.mass)
    slow = Ittc57(length=100.0, wetted_surface=2000.0, residuary_coefficient=0.8)
    assert "a hull particular in the wrong unit" in questions(slow, 5e6)


def test_ittc57_takes_the_negative_correlation_allowance_of_large_ships():
    # a new user's review: C_A < 0, usual for large ships, was refused as "must be >= 0"
    curve = Ittc57(length=300.0, wetted_surface=20000.0, correlation_allowance=-2e-4)
    assert curve.certified and not curve.increasing  # C_F falls, so R turns at some Re
    for u_a, u_b in [(0.0, 12.0), (-4.0, 1.0), (5.0, 6.0)]:
        bound = curve.slope_bound(u_a, u_b)
        assert _largest_quotient(curve, u_a, u_b) <= bound, (u_a, u_b)
    assert np.all(np.diff(curve(np.linspace(0.0, 15.0, 1501))) > 0.0)  # at ship speeds
    with pytest.raises(ParameterError, match=r"total coefficient .* <= 0 at Re = 1e\+10"):
        Ittc57(length=300.0, wetted_surface=20000.0, correlation_allowance=-0.01)


def test_absurd_intervals_get_a_parameter_error_not_nan_or_an_overflow():
    # a hostile review: (-1e308, 1e308) gave nan for Ittc57 and OverflowError here
    for curve in (HoltropMennen(**HM82_SHIP), hm82(),
                  Ittc57(length=100.0, wetted_surface=2000.0, correlation_allowance=-1e-4)):
        for u_a, u_b in [(-1e308, 1e308), (1e300, 1e301), (math.nan, 1.0), (5.0, 1.0),
                         (0.0, math.inf)]:
            with pytest.raises(ParameterError):
                curve.slope_bound(u_a, u_b)
