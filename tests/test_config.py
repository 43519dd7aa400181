"""Tests of fuzzyship.config: loading, validation errors, units, round trips, tuned files."""

from __future__ import annotations

import copy
import dataclasses
import math
import re
import types
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from numpy.testing import assert_allclose

from fuzzyship import ConfigError, ParameterError, UnitsWarning
from fuzzyship.config import (
    KNOT,
    PARAM_KIND,
    load,
    load_config,
    load_model,
    model_from_dict,
    model_to_dict,
    save_model,
    unit_questions,
    write_fitted,
    write_tuned,
)
from fuzzyship.curves import PolynomialResistance, PowerLaw, TabulatedResistance
from fuzzyship.hull import GRAVITY
from fuzzyship.membership import SHAPES, Membership
from fuzzyship.model import Regime, SurgeModel
from fuzzyship.uncertainty import KEYS as UNCERTAINTY_KEYS
from fuzzyship.uncertainty import Uncertainty

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
# tests of unit conversion on ships whose numbers are only easy to check, not physical:
# their drag is several times their weight, which load_model asks about
MADE_UP_SHIP = pytest.mark.filterwarnings("ignore::fuzzyship.errors.UnitsWarning")
CONFIG_FILES = sorted(CONFIGS.glob("*.yaml"))

# A small valid config in SI units: two overlapping regimes on [0, 10] m/s.
BASE = {
    "name": "test ship",
    "mass": 1000.0,
    "added_mass": 100.0,
    "resistance": {"law": "power", "coefficient": 50.0, "exponent": 2.0},
    "speed_range": [0.0, 10.0],
    "tolerance": 0.5,
    "regimes": [
        {"name": "slow", "membership": {"shape": "trapmf", "params": [0.0, 0.0, 4.0, 6.0]},
         "tune": {"free": [2, 3], "bounds": [[3.0, 5.0], [5.0, 7.0]]}},
        {"name": "fast", "membership": {"shape": "trapmf", "params": [4.0, 6.0, 10.0, 10.0]}},
    ],
    "propeller": {"diameter": 1.0, "kt": [0.5, -0.4], "wake_fraction": 0.1,
                  "thrust_deduction": 0.1, "water_density": 1025.0, "max_rpm": 600.0},
    "manoeuvres": [
        {"name": "push", "thrust": [2000.0, 3000.0], "times": [0.0, 10.0], "u0": 1.0,
         "duration": 60.0},
        {"name": "spin", "rpm": [300.0], "times": [0.0], "u0": 0.0, "duration": 60.0},
    ],
}


def write(tmp_path, data, name="ship.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def write_text(tmp_path, text, name="ship.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def expect_error(path, key, match):
    """Loading ``path`` raises a ConfigError naming the file and ``key``."""
    with pytest.raises(ConfigError, match=match) as info:
        load_model(path)
    message = str(info.value)
    assert isinstance(info.value, ValueError)
    assert path.name in message, message
    assert info.value.key == key, message
    if key is not None:
        assert f"key {key!r}" in message, message
    return message


def models_equal(a: SurgeModel, b: SurgeModel) -> None:
    """Every field of two models is the same (floats bit for bit)."""
    assert a.name == b.name
    assert a.mass == b.mass and a.added_mass == b.added_mass
    assert a.speed_range == b.speed_range and a.tolerance == b.tolerance
    assert a.curve == b.curve
    assert a.regimes == b.regimes
    assert a.propeller == b.propeller
    assert (a.uncertainty is None) == (b.uncertainty is None)
    if a.uncertainty is not None:
        for name in UNCERTAINTY_KEYS:
            ia, ib = getattr(a.uncertainty, name), getattr(b.uncertainty, name)
            assert (ia is None) == (ib is None), name
            if ia is not None:
                assert (float(ia[0]), float(ia[1])) == (float(ib[0]), float(ib[1])), name
    assert len(a.rules) == len(b.rules)
    for ra, rb in zip(a.rules, b.rules, strict=True):
        assert ra.interval == rb.interval and ra.hat == rb.hat
        assert ra.slope == rb.slope and ra.nominal_intercept == rb.nominal_intercept


# --- the shipped configs ---------------------------------------------------------------


@pytest.mark.parametrize("path", CONFIG_FILES, ids=lambda p: p.stem)
def test_shipped_configs_load(path):
    loaded = load(path)
    model = loaded.model
    assert isinstance(model, SurgeModel)
    assert model.worst_band <= model.tolerance * (1 + 1e-9)
    lo, hi = model.speed_range
    u = np.linspace(lo, hi, 1001)
    assert_allclose(model.regime_weights(u).sum(axis=0), 1.0, rtol=1e-12)
    r_lo, r_hi = model.resistance_bounds(u)
    exact = model.curve(u)
    scale = np.max(np.abs(exact))
    assert np.all(r_lo <= exact + 1e-9 * scale) and np.all(exact <= r_hi + 1e-9 * scale)


def test_shipped_configs_ask_nothing_about_their_units():
    for path in CONFIG_FILES:
        with warnings.catch_warnings():
            warnings.simplefilter("error", UnitsWarning)
            assert load(path).unit_questions == (), path.name


def test_a_unit_slip_loads_with_a_warning_naming_the_file_and_the_question(tmp_path):
    # a review: a mass in tonnes written as kg built a 1000-times-light ship without a
    # word outside `fuzzyship check`; load_model now asks, at the user's own line
    text = (CONFIGS / "container_ship.yaml").read_text()
    slip = tmp_path / "slip.yaml"
    slip.write_text(text.replace("mass: 21753716.0", "mass: 21753.716").replace(
        "added_mass: 653697.0", "added_mass: 653.697"))
    with pytest.warns(UnitsWarning) as caught:
        model = load_model(slip)
    assert [w.filename for w in caught] == [__file__, __file__]
    messages = [str(w.message) for w in caught]
    # the figures of the questions, from their definitions: L = m u^2 / R(u) and R / (m g)
    drag = float(model.curve(17.0))
    length, weight = model.total_mass * 17.0**2 / drag, model.mass * GRAVITY
    assert f"{length:.3g}" == "3.38" and f"{drag / weight:.3g}" == "8.99"  # 3.4 km and 0.009
    assert messages[0].startswith(f"{slip}: mass: the coasting length m u^2/R(u) at u = 17 "
                                  f"m/s is {length:.3g} m, short for a vessel of "
                                  f"{model.mass:.4g} kg")
    assert messages[1].startswith(f"{slip}: resistance: R(u) at u = 17 m/s is {drag:.4g} N, "
                                  f"{drag / weight:.3g} times the ship's weight "
                                  f"({weight:.4g} N")
    # the same questions from the function, and from a mapping (no file to name)
    assert unit_questions(model) == tuple(m.removeprefix(f"{slip}: ") for m in messages)
    data = load_config(slip)
    with pytest.warns(UnitsWarning) as caught:
        assert model_from_dict(data).unit_questions == unit_questions(model)
    assert [str(w.message) for w in caught] == list(unit_questions(model))
    # asked in the file's units, SI beside them, with the slips those units allow
    in_kn = unit_questions(model, {"force": "kN"})[1]
    assert "1917 kN (= 1.917e+06 N)" in in_kn
    assert in_kn.endswith("is a mass in tonnes given as kg or the resistance in N given "
                          "under units: {force: kN}?")
    # a mass in kg under units: {mass: tonnes}: a coasting length of thousands of km
    heavy = load_config(CONFIGS / "container_ship.yaml")
    heavy["units"] = {"mass": "tonnes"}
    with pytest.warns(UnitsWarning, match=r"mass: the coasting length m u\^2/R\(u\) at u = "
                      r"17 m/s is 3\.38e\+06 m, outside .* is a mass in kg given under "
                      r"units: \{mass: tonnes\} or the resistance in kN given as N\?"):
        model_from_dict(heavy)


def test_unit_questions_on_real_hulls_and_their_slips():
    # a hostile review's hulls: a tanker (also at berthing speeds), a tug, a planing
    # boat, a model boat and an astern-only range; each silent as it is, and asked about
    # with a factor 1000 in its mass or its force
    def hull(mass, coefficient, speeds):
        lo, hi = speeds
        return SurgeModel(mass=mass, curve=PowerLaw(coefficient, 2.0), speed_range=speeds,
                          tolerance=0.05 * max(abs(lo), abs(hi)),
                          regimes=[Regime("all", Membership("trapmf", (lo, lo, hi, hi)))])

    hulls = {"tanker": (3.2e8, 23437.0, (0.0, 8.0)), "berthing": (3.2e8, 23437.0, (0.0, 0.15)),
             "tug": (5e5, 2449.0, (0.0, 7.0)), "planing": (5e3, 25.0, (0.0, 20.0)),
             "model boat": (23.8, 7.9, (0.0, 1.0)), "astern": (2.2e7, 6632.8, (-6.0, 0.0))}
    for name, (mass, k, speeds) in hulls.items():
        assert unit_questions(hull(mass, k, speeds)) == (), name
        if name != "model boat":  # made 1000 times heavier, it looks like a ship
            assert unit_questions(hull(mass * 1000.0, k, speeds)), name  # kg under tonnes
            assert unit_questions(hull(mass, k / 1000.0, speeds)), name  # kN given as N
        assert unit_questions(hull(mass / 1000.0, k, speeds)), name  # tonnes as kg

def test_shipped_configs_are_the_expected_set():
    assert {p.stem for p in CONFIG_FILES} >= {"container_ship", "cybership2", "paper_example",
                                              "container_ship_uncertain"}


def test_container_ship_uncertain_is_the_container_ship_with_intervals():
    plain = load(CONFIGS / "container_ship.yaml")
    loaded = load(CONFIGS / "container_ship_uncertain.yaml")
    model = loaded.model
    # the same ship: everything but the name, the uncertainty and one manoeuvre
    models_equal(dataclasses.replace(plain.model, name=model.name, uncertainty=None),
                 dataclasses.replace(model, uncertainty=None))
    unc = model.uncertainty
    interval = {name: tuple(float(x) for x in getattr(unc, name)) for name in UNCERTAINTY_KEYS
                if getattr(unc, name) is not None}
    m = plain.model.total_mass
    assert interval == {
        "resistance_factor": (0.85, 1.15),
        "mass": (pytest.approx(0.95 * m, rel=1e-12), pytest.approx(1.05 * m, rel=1e-12)),
        "current": (-0.5, 0.0),
        "wake_fraction": (0.15, 0.22),
        "thrust_deduction": (0.15, 0.20),
    }
    prop = model.propeller
    assert interval["wake_fraction"][0] < prop.wake_fraction < interval["wake_fraction"][1]
    assert (interval["thrust_deduction"][0] < prop.thrust_deduction
            < interval["thrust_deduction"][1])
    text = (CONFIGS / "container_ship_uncertain.yaml").read_text()
    assert "ILLUSTRATIVE" in text and "22407413 kg" in text
    assert [m.name for m in loaded.manoeuvres][1] == "70 to 140 rpm"
    # its manoeuvres keep every bound of the family inside the speed range
    for man in loaded.manoeuvres:
        t, inputs = man.inputs(301)
        assert model.simulate(t=t, u0=man.u0, **inputs).ok, man.name


def test_container_ship_has_a_propeller_and_rpm_manoeuvres():
    loaded = load(CONFIGS / "container_ship.yaml")
    prop = loaded.model.propeller
    assert prop is not None
    assert prop.diameter == 6.533 and prop.kt == (0.527, -0.455)
    assert prop.wake_fraction == 0.184 and prop.thrust_deduction == 0.175
    assert prop.max_shaft_speed == pytest.approx(160.0 / 60.0, rel=1e-15)
    # the file's rpm manoeuvres load in SI: shaft speeds in rev/s
    assert [m.kind for m in loaded.manoeuvres] == ["shaft_speed"] * 3
    assert loaded.manoeuvres[0].values[-1] == 2.0  # 120 rpm
    assert [s.regime for s in loaded.tune] == ["manoeuvring", "sea"]
    assert loaded.tune[0].free == (2, 3)
    assert loaded.tune[0].bounds == ((3.0, 6.5), (6.5, 10.0))


def test_cybership_polynomial_and_paper_example_single_rule():
    ship = load_model(CONFIGS / "cybership2.yaml")
    assert isinstance(ship.curve, PolynomialResistance)
    assert ship.curve.coefficients == (0.7225, 1.3274, 5.8664)
    assert [r.name for r in ship.regimes] == ["astern", "manoeuvring", "sea"]
    paper = load_model(CONFIGS / "paper_example.yaml")
    assert len(paper.rules) == 1
    assert paper.rules[0].interval == (1.0, 4.0)
    assert paper.rules[0].speed_band == pytest.approx(0.45, rel=1e-12)


def test_base_config_loads(tmp_path):
    loaded = load(write(tmp_path, BASE))
    assert loaded.model.name == "test ship"
    assert loaded.model.total_mass == 1100.0
    assert loaded.tune[0].regime == "slow" and loaded.tune[0].free == (2, 3)
    assert [m.name for m in loaded.manoeuvres] == ["push", "spin"]
    assert loaded.units == {"speed": "m/s", "mass": "kg", "force": "N"}
    assert loaded.file.endswith("ship.yaml")


def test_model_from_dict_and_load_config(tmp_path):
    path = write(tmp_path, BASE)
    data = load_config(path)
    assert data["mass"] == 1000.0
    models_equal(model_from_dict(data).model, load_model(path))


# --- load -> save -> load ---------------------------------------------------------------


def _extra_models():
    curve = TabulatedResistance([0.0, 2.0, 4.0, 6.0, 8.0], [0.0, 150.0, 700.0, 1700.0, 3300.0])
    table = SurgeModel(
        mass=500.0, curve=curve, speed_range=(0.0, 8.0), tolerance=0.3,
        regimes=[Regime("low", Membership("zmf", (2.0, 5.0))),
                 Regime("high", Membership("smf", (2.0, 5.0)))],
        name="table ship",
    )
    sig = SurgeModel(
        mass=2.5e6, curve=PowerLaw(1234.5678, 2.3), speed_range=(0.0, 9.0), tolerance=0.4,
        regimes=[Regime("low", Membership("trapmf", (0.0, 0.0, 3.0, 5.0)),
                        nodes=(0.0, 0.7, 1.3, 2.0, 2.6, 3.2, 3.9, 4.5, 5.0)),
                 Regime("high", Membership("sigmf", (4.1, 3.7)))],
        added_mass=1.5e5, name="sigmoid ship",
    )
    return [table, sig]


@pytest.mark.parametrize("index", range(len(CONFIG_FILES) + 2))
def test_load_save_load_is_identity(tmp_path, index):
    if index < len(CONFIG_FILES):
        model = load_model(CONFIG_FILES[index])
    else:
        model = _extra_models()[index - len(CONFIG_FILES)]
    path = save_model(model, tmp_path / "saved.yaml")
    again = load_model(path)
    models_equal(model, again)
    # and once more: the written file is a fixed point
    path2 = save_model(again, tmp_path / "saved2.yaml")
    assert path2.read_text() == path.read_text()


@MADE_UP_SHIP
def test_uncertainty_section_in_the_file_units(tmp_path):
    data = copy.deepcopy(BASE)
    data["units"] = {"speed": "knots", "mass": "tonnes", "force": "kN"}
    data["speed_range"] = [0.0, 20.0]
    data["regimes"][0]["membership"]["params"] = [0.0, 0.0, 8.0, 12.0]
    data["regimes"][0].pop("tune")
    data["regimes"][1]["membership"]["params"] = [8.0, 12.0, 20.0, 20.0]
    data.pop("manoeuvres")
    data["uncertainty"] = {"resistance_factor": [0.9, 1.15], "mass": [1000.0, 1200.0],
                           "disturbance_force": [-0.05, 0.05], "current": [-1.0, 0.0],
                           "wake_fraction": [0.05, 0.15], "thrust_deduction": [0.05, 0.2]}
    model = load_model(write(tmp_path, data))
    unc = model.uncertainty
    got = {name: tuple(float(x) for x in getattr(unc, name)) for name in UNCERTAINTY_KEYS}
    assert got == {"resistance_factor": (0.9, 1.15), "mass": (1e6, 1.2e6),
                   "disturbance_force": (-50.0, 50.0), "current": (-KNOT, 0.0),
                   "wake_fraction": (0.05, 0.15), "thrust_deduction": (0.05, 0.2)}
    # written in SI, read back to the same intervals
    again = load_model(save_model(model, tmp_path / "si.yaml"))
    models_equal(model, again)
    assert yaml.safe_load((tmp_path / "si.yaml").read_text())["uncertainty"]["mass"] == [
        1e6, 1.2e6]
    # an empty section is no uncertainty; the simulation then carries the family
    data["uncertainty"] = {}
    assert load_model(write(tmp_path, data)).uncertainty is None
    # a mass interval 1,000 times off the ship's (in kg, in a file of tonnes) is named
    data["uncertainty"] = {"mass": [1.0, 1.2]}
    expect_error(write(tmp_path, data), "uncertainty.mass", r"917 times smaller.*units")


def test_uncertainty_is_written_after_the_propeller_and_only_its_keys(tmp_path):
    data = copy.deepcopy(BASE)
    data["uncertainty"] = {"current": [-0.5, 0.0], "resistance_factor": [0.9, 1.1]}
    model = load_model(write(tmp_path, data))
    written = model_to_dict(model)
    assert list(written)[-2:] == ["propeller", "uncertainty"]
    assert written["uncertainty"] == {"resistance_factor": [0.9, 1.1], "current": [-0.5, 0.0]}
    per_scenario = dataclasses.replace(model, uncertainty=Uncertainty(
        mass=(np.array([1000.0, 1100.0]), np.array([1200.0, 1300.0]))))
    with pytest.raises(ConfigError, match="per-scenario intervals .* cannot be written") as info:
        model_to_dict(per_scenario)
    assert info.value.key == "uncertainty.mass"


def test_save_writes_plain_si_yaml(tmp_path):
    path = save_model(load_model(CONFIGS / "container_ship.yaml"), tmp_path / "c.yaml")
    text = path.read_text()
    assert text.startswith("# fuzzyship surge model, SI units")
    data = yaml.safe_load(text)
    assert list(data)[:4] == ["name", "mass", "added_mass", "resistance"]
    assert data["propeller"]["max_rpm"] / 60.0 == load_model(path).propeller.max_shaft_speed


def test_model_to_dict_refuses_a_plain_callable():
    model = SurgeModel(mass=1.0, curve=lambda u: u * abs(u), speed_range=(0.0, 2.0),
                       tolerance=0.5, regimes=[Regime("all", Membership("trapmf",
                                                                        (0, 0, 2, 2)))])
    with pytest.raises(ConfigError, match="CallableResistance cannot be written"):
        model_to_dict(model)


# --- units ---------------------------------------------------------------------------------


@MADE_UP_SHIP
def test_knots_tonnes_kn_power_law(tmp_path):
    data = copy.deepcopy(BASE)
    data["units"] = {"speed": "knots", "mass": "tonnes", "force": "kN"}
    data["mass"], data["added_mass"] = 2.0, 0.5
    data["resistance"] = {"law": "power", "coefficient": 0.8, "exponent": 2.2}
    data["speed_range"] = [0.0, 20.0]
    data["tolerance"] = 0.2
    data["regimes"] = [
        {"name": "slow", "membership": {"shape": "trapmf", "params": [0.0, 0.0, 8.0, 12.0]},
         "tune": {"free": [2], "bounds": [[6.0, 9.0]]}},
        {"name": "fast", "membership": {"shape": "trapmf", "params": [8.0, 12.0, 20.0, 20.0]},
         "nodes": [8.0, 12.0, 16.0, 20.0]},
    ]
    data["manoeuvres"] = [{"name": "push", "thrust": [30.0], "times": [0.0], "u0": 5.0,
                           "duration": 100.0}]
    data["tolerance"] = 5.0  # wide, so that the given nodes meet it
    loaded = load(write(tmp_path, data))
    m = loaded.model
    assert m.mass == 2000.0 and m.added_mass == 500.0
    assert m.speed_range == (0.0, 20.0 * KNOT)
    assert m.tolerance == pytest.approx(5.0 * KNOT, rel=1e-15)
    # R [kN] = 0.8 * u[kn]**2.2  <=>  R [N] = 800 (u/KNOT)**2.2
    u = np.array([0.5, 3.0, 7.5])
    assert_allclose(m.curve(u), 800.0 * (u / KNOT) ** 2.2, rtol=1e-13)
    assert m.regimes[0].membership.params == pytest.approx([0.0, 0.0, 8 * KNOT, 12 * KNOT],
                                                           rel=1e-15)
    assert m.regimes[1].nodes == pytest.approx([x * KNOT for x in (8, 12, 16, 20)], rel=1e-15)
    assert loaded.tune[0].bounds[0] == pytest.approx((6 * KNOT, 9 * KNOT), rel=1e-15)
    (push,) = loaded.manoeuvres
    assert push.u0 == pytest.approx(5 * KNOT, rel=1e-15) and push.values == (30000.0,)
    assert loaded.units == {"speed": "knots", "mass": "tonnes", "force": "kN"}


@MADE_UP_SHIP
def test_knots_table_and_polynomial(tmp_path):
    data = copy.deepcopy(BASE)
    data["units"] = {"speed": "kn", "force": "kN"}
    data["resistance"] = {"law": "table", "speed": [0.0, 5.0, 10.0, 15.0, 20.0],
                          "force": [0.0, 10.0, 45.0, 110.0, 200.0]}
    data["speed_range"] = [0.0, 20.0]
    data["regimes"] = [{"name": "all", "membership": {"shape": "trapmf",
                                                      "params": [0.0, 0.0, 20.0, 20.0]}}]
    del data["manoeuvres"]
    m = load_model(write(tmp_path, data))
    assert isinstance(m.curve, TabulatedResistance)
    assert_allclose(m.curve.speed, np.array([0, 5, 10, 15, 20]) * KNOT, rtol=1e-15)
    assert_allclose(m.curve(np.array([5, 10, 15]) * KNOT), [1e4, 4.5e4, 1.1e5], rtol=1e-12)

    data["resistance"] = {"law": "polynomial", "coefficients": [1.0, 0.5, 0.01]}
    m = load_model(write(tmp_path, data))
    u = np.array([0.3, 2.0, 9.0])  # m/s
    ukn = u / KNOT
    assert_allclose(m.curve(u), 1000.0 * (1.0 * ukn + 0.5 * ukn**2 + 0.01 * ukn**3),
                    rtol=1e-13)


@pytest.mark.parametrize("shape", sorted(PARAM_KIND))
def test_every_shape_converts_from_knots(tmp_path, shape):
    params = {
        "trimf": [2.0, 6.0, 10.0], "trapmf": [2.0, 4.0, 8.0, 10.0],
        "pimf": [2.0, 4.0, 8.0, 10.0], "smf": [2.0, 8.0], "zmf": [2.0, 8.0],
        "gaussmf": [6.0, 2.0], "gauss2mf": [4.0, 1.0, 8.0, 2.0], "gbellmf": [3.0, 2.0, 6.0],
        "sigmf": [6.0, 0.8], "dsigmf": [3.0, 1.5, 8.0, 1.5], "psigmf": [3.0, 1.5, 8.0, -1.5],
    }[shape]
    data = copy.deepcopy(BASE)
    data["units"] = {"speed": "knots"}
    data["speed_range"] = [0.0, 12.0]
    data["tolerance"] = 2.0
    data["regimes"] = [
        {"name": "probe", "membership": {"shape": shape, "params": params}},
        {"name": "cover", "membership": {"shape": "trapmf", "params": [0.0, 0.0, 12.0, 12.0]}},
    ]
    data.pop("manoeuvres")
    mf = load_model(write(tmp_path, data)).regimes[0].membership
    in_knots = Membership(shape, tuple(params))
    ukn = np.linspace(0.0, 12.0, 97)
    # the same function of speed, whichever unit it is written in
    assert_allclose(mf(ukn * KNOT), in_knots(ukn), rtol=1e-12, atol=1e-14)
    assert len(PARAM_KIND[shape]) == len(SHAPES[shape].param_names)


@MADE_UP_SHIP
def test_sigmf_slope_is_inverse_speed(tmp_path):
    data = copy.deepcopy(BASE)
    data["units"] = {"speed": "knots"}
    data["regimes"][1]["membership"] = {"shape": "sigmf", "params": [10.0, 0.5]}
    data["speed_range"] = [0.0, 19.0]
    data.pop("manoeuvres")
    data["regimes"][0] = {"name": "slow", "membership": {"shape": "zmf", "params": [5.0, 15.0]}}
    mf = load_model(write(tmp_path, data)).regimes[1].membership
    assert mf.params == pytest.approx((10.0 * KNOT, 0.5 / KNOT), rel=1e-15)


@pytest.mark.parametrize("unit, factor", [("m/s", 1.0), ("knots", KNOT), ("kn", KNOT)])
def test_speed_units(tmp_path, unit, factor):
    data = copy.deepcopy(BASE)
    data["units"] = {"speed": unit}
    data.pop("manoeuvres")
    m = load_model(write(tmp_path, data))
    assert m.speed_range[1] == 10.0 * factor


# --- every error ------------------------------------------------------------------------------


def _set(path_keys, value):
    def mutate(d):
        target = d
        for k in path_keys[:-1]:
            target = target[k]
        target[path_keys[-1]] = value

    return mutate


def _delete(path_keys):
    def mutate(d):
        target = d
        for k in path_keys[:-1]:
            target = target[k]
        del target[path_keys[-1]]

    return mutate


def _slow(**item):
    return _set(["regimes", 0], {"name": "slow", **item})


_SLOW_MF = {"shape": "trapmf", "params": [0.0, 0.0, 4.0, 6.0]}

ERRORS = [
    # missing required keys
    *[(f"missing {k}", _delete([k]), k, "is required but missing")
      for k in ("mass", "resistance", "speed_range", "tolerance", "regimes")],
    ("missing law", _delete(["resistance", "law"]), "resistance.law", "is required"),
    ("missing coefficient", _delete(["resistance", "coefficient"]), "resistance.coefficient",
     "is required"),
    ("missing regime name", _delete(["regimes", 1, "name"]), "regimes[1].name", "required"),
    ("missing membership", _delete(["regimes", 1, "membership"]), "regimes[1].membership",
     "required"),
    ("missing params", _delete(["regimes", 1, "membership", "params"]),
     "regimes[1].membership.params", "required"),
    ("missing shape", _delete(["regimes", 1, "membership", "shape"]),
     "regimes[1].membership.shape", "required"),
    # unknown keys, with did-you-mean
    ("unknown top key", _set(["masss"], 1.0), "masss", "did you mean 'mass'"),
    ("unknown key, no hint", _set(["colour"], "red"), "colour", "unknown key 'colour'. Allowed"),
    ("unknown resistance key", _set(["resistance", "coeficient"], 1.0),
     "resistance.coeficient", "did you mean 'coefficient'"),
    ("unknown regime key", _set(["regimes", 0, "nodse"], [0.0, 6.0]), "regimes[0].nodse",
     "did you mean 'nodes'"),
    ("unknown membership key", _set(["regimes", 0, "membership", "parms"], [1]),
     "regimes[0].membership.parms", "did you mean 'params'"),
    # wrong types
    ("mass text", _set(["mass"], "heavy"), "mass", r"must be a number, got 'heavy' \(str\)"),
    ("mass quoted number", _set(["mass"], "2.3"), "mass",
     "it is quoted, so YAML reads it as text: write 2.3 without quotes"),
    ("mass with unit", _set(["mass"], "150 tonnes"), "mass",
     "declare the unit once under 'units:'"),
    ("mass with a bare exponent", _set(["mass"], "2.3e"), "mass",
     "ends in an exponent without digits: write 2.3, or for example 2.3e3"),
    ("mass bool", _set(["mass"], True), "mass", "must be a number, got True"),
    ("mass list", _set(["mass"], [1.0]), "mass", "must be a number"),
    ("speed_range scalar", _set(["speed_range"], 10.0), "speed_range", "must be a list of"),
    ("regimes mapping", _set(["regimes"], {"name": "x"}), "regimes", "non-empty list"),
    ("regimes empty", _set(["regimes"], []), "regimes", "non-empty list"),
    ("regime not mapping", _set(["regimes", 0], "slow"), "regimes[0]", "must be a mapping"),
    ("membership not mapping", _set(["regimes", 0, "membership"], None),
     "regimes[0].membership", "must be a mapping"),
    ("regime name number", _set(["regimes", 0, "name"], 7), "regimes[0].name",
     "non-empty string"),
    ("name empty", _set(["name"], " "), "name", "non-empty string"),
    ("params text", _set(["regimes", 0, "membership", "params"], "0 0 4 6"),
     "regimes[0].membership.params", "must be a list"),
    ("param text", _set(["regimes", 0, "membership", "params", 2], "four"),
     "regimes[0].membership.params[2]", "must be a number"),
    # NaN and inf (YAML .nan / .inf)
    ("mass nan", _set(["mass"], math.nan), "mass", r"must be a finite number, got nan"),
    ("tolerance inf", _set(["tolerance"], math.inf), "tolerance", "finite"),
    ("speed_range inf", _set(["speed_range", 1], math.inf), "speed_range[1]", "finite"),
    ("coefficient -inf", _set(["resistance", "coefficient"], -math.inf),
     "resistance.coefficient", "finite"),
    ("param nan", _set(["regimes", 1, "membership", "params", 0], math.nan),
     "regimes[1].membership.params[0]", "finite"),
    ("u0 nan", _set(["manoeuvres", 0, "u0"], math.nan), "manoeuvres[0].u0", "finite"),
    # signs and ranges of scalars
    ("negative mass", _set(["mass"], -5.0), "mass", r"must be > 0, got -5.0"),
    ("zero mass", _set(["mass"], 0), "mass", "must be > 0"),
    ("negative added mass", _set(["added_mass"], -1.0), "added_mass", "must be >= 0"),
    ("zero tolerance", _set(["tolerance"], 0.0), "tolerance", "must be > 0"),
    ("negative exponent", _set(["resistance", "exponent"], -2.0), "resistance.exponent", "> 0"),
    ("zero coefficient", _set(["resistance", "coefficient"], 0.0), "resistance.coefficient",
     "> 0"),
    # resistance law
    ("bad law", _set(["resistance", "law"], "powr"), "resistance.law",
     "unknown law 'powr' \\(did you mean 'power'\\?\\); allowed: power, table, polynomial"),
    ("law number", _set(["resistance", "law"], 2), "resistance.law", "unknown law 2"),
    ("resistance scalar", _set(["resistance"], 5.0), "resistance", "must be a mapping"),
    ("power key in table", _set(["resistance"], {"law": "table", "speed": [0, 1, 2],
                                                 "force": [0, 1, 4], "exponent": 2}),
     "resistance.exponent", "unknown key"),
    ("table too short", _set(["resistance"], {"law": "table", "speed": [0.0, 10.0],
                                              "force": [0.0, 5000.0]}),
     "resistance.speed", "at least 3 numbers, got 2"),
    ("table lengths", _set(["resistance"], {"law": "table", "speed": [0.0, 5.0, 10.0],
                                            "force": [0.0, 1.0, 4.0, 9.0]}),
     "resistance.force", "3 speeds but 4 forces"),
    ("table speed not monotone", _set(["resistance"], {"law": "table",
                                                       "speed": [0.0, 6.0, 5.0, 10.0],
                                                       "force": [0.0, 1.0, 2.0, 5.0]}),
     "resistance.speed[2]", r"increase strictly, but resistance.speed\[2\] = 5.0 follows"),
    ("table force not monotone", _set(["resistance"], {"law": "table",
                                                       "speed": [0.0, 5.0, 10.0],
                                                       "force": [0.0, 3.0, 3.0]}),
     "resistance.force[2]", "increase strictly with speed"),
    ("table too narrow", _set(["resistance"], {"law": "table", "speed": [0.0, 4.0, 8.0],
                                               "force": [0.0, 800.0, 3200.0]}),
     "speed_range", "leaves the resistance table's speeds"),
    ("polynomial negative", _set(["resistance"], {"law": "polynomial",
                                                  "coefficients": [1.0, -2.0]}),
     "resistance.coefficients[1]", "must be >= 0"),
    ("polynomial zero", _set(["resistance"], {"law": "polynomial", "coefficients": [0, 0.0]}),
     "resistance.coefficients", "at least one coefficient > 0"),
    ("polynomial empty", _set(["resistance"], {"law": "polynomial", "coefficients": []}),
     "resistance.coefficients", "at least 1 number, got 0"),
    # speed range
    ("speed_range 3", _set(["speed_range"], [0.0, 5.0, 10.0]), "speed_range",
     "exactly 2 numbers, got 3"),
    ("speed_range reversed", _set(["speed_range"], [10.0, 0.0]), "speed_range",
     "low < high, got \\[10.0, 0.0\\]"),
    # memberships
    ("unknown shape", _set(["regimes", 0, "membership", "shape"], "trapezoid"),
     "regimes[0].membership.shape", r"unknown shape 'trapezoid'.*; allowed: dsigmf, gauss2mf"),
    ("shape typo", _set(["regimes", 0, "membership", "shape"], "trapmff"),
     "regimes[0].membership.shape", "did you mean 'trapmf'"),
    ("params count", _set(["regimes", 0, "membership", "params"], [0.0, 4.0, 6.0]),
     "regimes[0].membership.params", r"trapmf needs 4 parameters \(a, b, c, d\), got 3"),
    ("unsorted params", _set(["regimes", 0, "membership", "params"], [0.0, 5.0, 4.0, 6.0]),
     "regimes[0].membership.params", "must satisfy a <= b <= c <= d, but b = 5.0 > c = 4.0"),
    ("zero width", _slow(membership={"shape": "trimf", "params": [3.0, 3.0, 3.0]}),
     "regimes[0].membership.params", "zero width"),
    ("sigmf zero slope", _set(["regimes", 1, "membership"],
                              {"shape": "sigmf", "params": [5.0, 0.0]}),
     "regimes[1].membership.params", "must be non-zero"),
    ("gaussmf sigma", _set(["regimes", 1, "membership"],
                           {"shape": "gaussmf", "params": [5.0, -1.0]}),
     "regimes[1].membership.params", "standard deviation\\) must be > 0"),
    ("gap", _slow(membership={"shape": "trapmf", "params": [0.0, 0.0, 3.0, 3.5]}),
     "regimes[0].membership.params",
     r"no regime fires at u = [\d.]+ m/s .*'slow' \(regimes\[0\]\) ends at 3.5 m/s; "
     r"'fast' \(regimes\[1\]\) starts at 4 m/s"),
    ("support below range", _set(["regimes", 0, "membership", "params"],
                                 [-1.0, 0.0, 4.0, 6.0]),
     "regimes[0].membership.params", r"support \[-1 m/s, 6 m/s\] leaves speed_range"),
    ("support above range", _set(["regimes", 1, "membership", "params"],
                                 [4.0, 6.0, 10.0, 12.0]),
     "regimes[1].membership.params", "leaves speed_range"),
    ("duplicate regime", _set(["regimes", 1, "name"], "slow"), "regimes[1].name",
     "'slow' is already the name of regimes\\[0\\]"),
    # rule nodes
    ("nodes not increasing", _slow(membership=_SLOW_MF, nodes=[0.0, 3.0, 2.0, 6.0]),
     "regimes[0].nodes[2]", "increase strictly"),
    ("nodes wrong ends", _slow(membership=_SLOW_MF, nodes=[0.0, 3.0, 5.0]),
     "regimes[0].nodes", "must run from 0 m/s to 6 m/s"),
    ("nodes too short", _slow(membership=_SLOW_MF, nodes=[0.0]), "regimes[0].nodes",
     "at least 2 numbers"),
    ("nodes break tolerance", _slow(membership=_SLOW_MF, nodes=[0.0, 6.0]),
     "regimes[0].nodes", "above tolerance 0.5 m/s; move or add nodes"),
    # units
    ("bad speed unit", _set(["units"], {"speed": "furlongs"}), "units.speed",
     "unknown unit 'furlongs'; allowed: m/s, knots, kn, knot, kt, kts, km/h, mph"),
    ("unit typo", _set(["units"], {"speed": "knts"}), "units.speed", "did you mean 'knots'"),
    ("bad force unit", _set(["units"], {"force": "lbf"}), "units.force", "allowed: N, kN, MN"),
    ("unknown unit quantity", _set(["units"], {"length": "m"}), "units.length",
     "unknown key 'length'"),
    ("units scalar", _set(["units"], "knots"), "units", "must be a mapping"),
    # tune specs
    ("tune free missing", _set(["regimes", 0, "tune"], {"bounds": [[3.0, 5.0]]}),
     "regimes[0].tune.free", "required"),
    ("tune free scalar", _set(["regimes", 0, "tune"], {"free": 2}), "regimes[0].tune.free",
     "non-empty list of indices 0..3"),
    ("tune index range", _set(["regimes", 0, "tune"], {"free": [4]}),
     "regimes[0].tune.free[0]", r"index 0..3 into params \['a', 'b', 'c', 'd'\], got 4"),
    ("tune index float", _set(["regimes", 0, "tune"], {"free": [1.5]}),
     "regimes[0].tune.free[0]", "got 1.5"),
    ("tune index twice", _set(["regimes", 0, "tune"], {"free": [2, 2]}),
     "regimes[0].tune.free[1]", "repeats index 2"),
    ("tune bounds count", _set(["regimes", 0, "tune"], {"free": [2, 3], "bounds": [[3, 5]]}),
     "regimes[0].tune.bounds", "one \\[low, high\\] pair per free index \\(2\\)"),
    ("tune bounds reversed", _set(["regimes", 0, "tune"], {"free": [2], "bounds": [[5, 3]]}),
     "regimes[0].tune.bounds[0]", "low < high"),
    ("tune bounds exclude", _set(["regimes", 0, "tune"], {"free": [2], "bounds": [[4.5, 5]]}),
     "regimes[0].tune.bounds[0]", r"must contain the current value of params\[2\] \(c = 4.0\)"),
    ("tune bounds nan", _set(["regimes", 0, "tune"], {"free": [2], "bounds": [[3, math.nan]]}),
     "regimes[0].tune.bounds[0][1]", "finite"),
    ("tune unknown key", _set(["regimes", 0, "tune"], {"free": [2], "bound": [[3, 5]]}),
     "regimes[0].tune.bound", "did you mean 'bounds'"),
    # propeller
    ("propeller scalar", _set(["propeller"], 6.5), "propeller", "must be a mapping"),
    ("propeller diameter missing", _delete(["propeller", "diameter"]), "propeller.diameter",
     "required"),
    ("propeller diameter negative", _set(["propeller", "diameter"], -1.0),
     "propeller.diameter", "> 0"),
    ("propeller kt empty", _set(["propeller", "kt"], []), "propeller.kt", "at least 1 number"),
    ("propeller kt0", _set(["propeller", "kt"], [0.0, 0.3]), "propeller.kt[0]",
     "bollard thrust coefficient, must be > 0"),
    ("propeller wake", _set(["propeller", "wake_fraction"], 1.0), "propeller.wake_fraction",
     r"must be in \[0, 1\), got 1.0"),
    ("propeller deduction", _set(["propeller", "thrust_deduction"], -0.1),
     "propeller.thrust_deduction", r"\[0, 1\)"),
    ("propeller density", _set(["propeller", "water_density"], 0.0), "propeller.water_density",
     "> 0"),
    ("propeller rpm typo", _set(["propeller", "max_rpms"], 100.0), "propeller.max_rpms",
     "did you mean 'max_rpm'"),
    # manoeuvres
    ("manoeuvres mapping", _set(["manoeuvres"], {"name": "x"}), "manoeuvres",
     "non-empty list"),
    ("manoeuvre not mapping", _set(["manoeuvres", 0], "push"), "manoeuvres[0]",
     "must be a mapping"),
    ("manoeuvre missing u0", _delete(["manoeuvres", 0, "u0"]), "manoeuvres[0].u0", "required"),
    ("manoeuvre missing duration", _delete(["manoeuvres", 0, "duration"]),
     "manoeuvres[0].duration", "required"),
    ("manoeuvre both", _set(["manoeuvres", 0, "rpm"], [100.0, 100.0]), "manoeuvres[0]",
     "exactly one of 'thrust'"),
    ("manoeuvre neither", _delete(["manoeuvres", 1, "rpm"]), "manoeuvres[1]",
     "exactly one of 'thrust'"),
    ("manoeuvre rpm without propeller", _delete(["propeller"]), "manoeuvres[1].rpm",
     "needs a 'propeller' section"),
    ("manoeuvre times", _set(["manoeuvres", 0, "times"], [5.0, 4.0]), "manoeuvres[0].times[1]",
     "not decrease"),
    ("manoeuvre triple time", _set(["manoeuvres", 0], {
        "name": "push", "thrust": [1.0, 2.0, 3.0], "times": [5.0, 5.0, 5.0], "u0": 1.0,
        "duration": 60.0}), "manoeuvres[0].times[2]", "appears three times"),
    ("manoeuvre negative time", _set(["manoeuvres", 0, "times"], [-1.0, 5.0]),
     "manoeuvres[0].times[0]", ">= 0 s"),
    ("manoeuvre values length", _set(["manoeuvres", 0, "thrust"], [1.0]),
     "manoeuvres[0].thrust", "exactly 2 numbers, got 1"),
    ("manoeuvre u0 outside", _set(["manoeuvres", 0, "u0"], 12.0), "manoeuvres[0].u0",
     r"12.0 is outside speed_range \[0 m/s, 10 m/s\]"),
    ("manoeuvre rpm above max", _set(["manoeuvres", 1, "rpm"], [700.0]),
     "manoeuvres[1].rpm[0]", "700.0 rev/min exceeds propeller.max_rpm = 600"),
    ("manoeuvre duration zero", _set(["manoeuvres", 0, "duration"], 0.0),
     "manoeuvres[0].duration", "> 0"),
    ("manoeuvre duplicate name", _set(["manoeuvres", 1, "name"], "push"),
     "manoeuvres[1].name", "already the name of manoeuvres\\[0\\]"),
    ("manoeuvre unknown key", _set(["manoeuvres", 0, "thrusts"], [1.0]),
     "manoeuvres[0].thrusts", "did you mean 'thrust'"),
    # uncertainty
    ("uncertainty list", _set(["uncertainty"], [0.9, 1.1]), "uncertainty", "must be a mapping"),
    ("uncertainty typo", _set(["uncertainty"], {"resistance": [0.9, 1.1]}),
     "uncertainty.resistance", "unknown key 'resistance'; did you mean 'resistance_factor'"),
    ("uncertainty scalar", _set(["uncertainty"], {"mass": 1000.0}), "uncertainty.mass",
     r"must be an interval \[low, high\] \[kg\], a list of exactly 2 numbers such as "
     r"\[1.0, 2.0\], got float 1000.0"),
    ("uncertainty three numbers", _set(["uncertainty"], {"current": [-0.5, 0.0, 0.5]}),
     "uncertainty.current", r"\[m/s\], a list of exactly 2 numbers .* got list \[-0.5, 0.0, 0.5\]"),
    ("uncertainty text", _set(["uncertainty"], {"mass": [1000.0, "heavy"]}),
     "uncertainty.mass[1]", "must be a number, got 'heavy'"),
    ("uncertainty nan", _set(["uncertainty"], {"disturbance_force": [-1.0, math.nan]}),
     "uncertainty.disturbance_force[1]", "must be a finite number"),
    ("uncertainty inverted", _set(["uncertainty"], {"resistance_factor": [1.2, 0.9]}),
     "uncertainty.resistance_factor", r"must be \[low, high\] with low <= high, got \[1.2, 0.9\]"),
    ("uncertainty factor zero", _set(["uncertainty"], {"resistance_factor": [0.0, 1.1]}),
     "uncertainty.resistance_factor",
     r"must be > 0 at both ends \(a factor on the resistance R\(u\)\), got \[0.0, 1.1\]"),
    ("uncertainty mass through zero", _set(["uncertainty"], {"mass": [-100.0, 1200.0]}),
     "uncertainty.mass",
     r"must be > 0 at both ends \(the total mass, added mass included\), got \[-100.0, 1200.0\]"),
    ("uncertainty mass zero", _set(["uncertainty"], {"mass": [0, 1200.0]}), "uncertainty.mass",
     "must be > 0 at both ends"),
    ("uncertainty wake one", _set(["uncertainty"], {"wake_fraction": [0.1, 1.0]}),
     "uncertainty.wake_fraction", r"must lie in \[0, 1\), got \[0.1, 1.0\]"),
    ("uncertainty deduction negative", _set(["uncertainty"], {"thrust_deduction": [-0.1, 0.2]}),
     "uncertainty.thrust_deduction", r"must lie in \[0, 1\)"),
    ("uncertainty wake without propeller",
     lambda d: (d.pop("propeller"), d.pop("manoeuvres"),
                d.update(uncertainty={"wake_fraction": [0.1, 0.2]})),
     "uncertainty.wake_fraction", "needs a 'propeller' section"),
    ("uncertainty current above 0", _set(["uncertainty"], {"current": [-0.5, 0.5]}),
     "uncertainty.current", r"\[-0.5, 0.5\] allows a current above 0, which makes the speed "
     r"through the water u - u_c negative near rest, but speed_range starts at 0 m/s \(no "
     r"astern range"),
    ("uncertainty current, quadratic K_T",
     lambda d: (d["propeller"].update(kt=[0.5, -0.4, -0.1]),
                d.update(uncertainty={"current": [-0.5, 0.0]})),
     "uncertainty.current", r"needs a propeller with a linear K_T .* propeller.kt has 3"),
]


@pytest.mark.parametrize("mutate, key, match", [e[1:] for e in ERRORS],
                         ids=[e[0] for e in ERRORS])
def test_config_errors(tmp_path, mutate, key, match):
    data = copy.deepcopy(BASE)
    mutate(data)
    expect_error(write(tmp_path, data, "bad_ship.yaml"), key, match)


def test_errors_in_knots_are_reported_in_knots(tmp_path):
    data = copy.deepcopy(BASE)
    data["units"] = {"speed": "knots"}
    data["speed_range"] = [0.0, 20.0]
    data["regimes"][0]["membership"]["params"] = [0.0, 0.0, 3.0, 3.5]
    data["regimes"][0].pop("tune")
    data.pop("manoeuvres")
    message = expect_error(write(tmp_path, data), "regimes[0].membership.params",
                           "no regime fires")
    assert "ends at 3.5 knots" in message and "starts at 4 knots" in message


def test_model_errors_in_knots_say_which_unit(tmp_path):
    data = copy.deepcopy(BASE)
    data["units"] = {"speed": "knots"}
    data["regimes"][0]["nodes"] = [0.0, 6.0]
    message = expect_error(write(tmp_path, data), "regimes[0].nodes", "above tolerance")
    assert "speeds in this message are in m/s; the file uses knots" in message


@pytest.mark.parametrize("text, key, match", [
    ("mass: 1.0\nresistance: {law: power\n", None, r"not valid YAML at line \d+, column \d+"),
    ("mass: [1.0, 2.0\n", None, "not valid YAML at line 2"),
    ("mass: 1.0\n  tolerance: 2\n", None, "not valid YAML at line 2, column 12"),
    ("mass: 1.0\n  tolerance: 2\n", None, "a line indented more than the key above it "
                                          "continues that key's value"),
    ("regimes:\n  - name: a\n   - name: b\n", None, "expected <block end>, but found "
     "'<block sequence start>' \\(check this line's indentation against the lines above"),
    ("mass: 1.0\ntolerance: 0.5\nmass: 2.0\n", "mass",
     "is given twice, at line 1 and again at line 3"),
    ("regimes:\n  - name: a\n    name: b\n", "regimes[0].name",
     "given twice, at line 2 and again at line 3"),
    ("a:\n  x: 1\n  b: {x: 2}\n  x: 3\n", "a.x", "given twice, at line 2 and again at line 4"),
    ("", None, "is empty; a config needs at least the keys mass"),
    ("- 1\n- 2\n", None, "must hold a mapping of keys at the top, got a list"),
    ("just text\n", None, "got a str"),
    ("name: x\nresistance:\n\tlaw: power\n", None,
     "YAML indents with spaces, never tabs: replace the tab by spaces"),
])
def test_yaml_level_errors(tmp_path, text, key, match):
    expect_error(write_text(tmp_path, text, "raw.yaml"), key, match)


@pytest.mark.parametrize("spelling, match", [
    ("1e400", "must be a finite number, got inf \\(YAML's .inf, or a number beyond the "
              "largest float"),
    ("150 kN", "write 150 and declare the unit once under 'units:' \\(units: {force: kN}\\)"),
    ("150 furlongs", "units: {mass: tonnes}; the units known are speed: m/s, "),
    (".nan", "must be a finite number, got nan"),
    (".NaN", "must be a finite number, got nan"),
    (".inf", "must be a finite number, got inf"),
    ("-.inf", "must be a finite number, got -inf"),
    ("'12'", "must be a number, got '12'"),
    ("'2.3'", "got '2.3' \\(str\\); it is quoted, so YAML reads it as text: write 2.3 without"),
    (".15e6", "got '.15e6' \\(str\\); YAML 1.2 does not read .15e6 as a number: write 150000.0"),
    ("null", "must be a number, got None"),
])
def test_yaml_special_numbers(tmp_path, spelling, match):
    # YAML 1.2 (ruamel.yaml): .nan and .inf are floats, quoted numbers are text
    rest = {k: v for k, v in BASE.items() if k != "mass"}
    text = yaml.safe_dump(rest, sort_keys=False) + f"mass: {spelling}\n"
    expect_error(write_text(tmp_path, text, "raw.yaml"), "mass", match)


def test_file_not_found(tmp_path):
    path = tmp_path / "missing.yaml"
    message = expect_error(path, None, "file not found")
    assert str(path) in message


def test_directory_is_refused(tmp_path):
    (tmp_path / "folder.yaml").mkdir()
    expect_error(tmp_path / "folder.yaml", None, "is a directory")


def test_non_utf8_is_refused(tmp_path):
    path = tmp_path / "latin.yaml"
    path.write_bytes(b"name: \xe9t\xe9\n")
    expect_error(path, None, "is not UTF-8 text")


def test_every_error_is_one_config_error_family(tmp_path):
    data = copy.deepcopy(BASE)
    data["mass"] = -1
    with pytest.raises(ValueError):
        load_model(write(tmp_path, data))
    # a deeper-layer ParameterError never leaks out as such
    data = copy.deepcopy(BASE)
    data["regimes"][1]["membership"] = {"shape": "dsigmf", "params": [3.0, 1.0, 8.0, 2.0]}
    with pytest.raises(ConfigError) as info:
        load_model(write(tmp_path, data))
    assert not isinstance(info.value, ParameterError)
    assert info.value.key == "regimes[1].membership.params"
    assert "must be equal" in str(info.value)


# --- write_tuned: the user's text with only tuned numbers replaced --------------------------

KNOTS_TEXT = """\
# A test ship written in knots.
name: knots ship   # label
units:
  speed: knots     # everything speed-like is in knots
mass: 1000.0
resistance: {law: power, coefficient: 13.0, exponent: 2.0}
speed_range: [0.0, 20.0]   # [kn]
tolerance: 2.0
regimes:
  # the slow regime
  - name: slow
    membership:
      shape: trapmf
      params:
        - 0.0     # a
        - 0.0     # b
        - 8.0     # c: tuned
        - 12.0    # d: tuned
    tune: {free: [2, 3], bounds: [[6.0, 10.0], [10.0, 14.0]]}
  - name: fast
    membership: {shape: sigmf, params: [10.0, 0.5]}   # slope in 1/kn
# the end
"""


def _keys_in_order(text):
    return [m.group(1) for m in re.finditer(r"^\s*-?\s*([a-z_]+):", text, re.M)]


def _retuned(model, regime_params):
    regimes = []
    for r in model.regimes:
        if r.name in regime_params:
            r = dataclasses.replace(r, membership=r.membership.with_params(regime_params[r.name]))
        regimes.append(r)
    return dataclasses.replace(model, regimes=tuple(regimes))


def test_write_tuned_keeps_comments_order_and_knots(tmp_path):
    source = write_text(tmp_path, KNOTS_TEXT, "knots.yaml")
    model = load_model(source)
    tuned = _retuned(model, {"slow": (0.0, 0.0, 9.0 * KNOT, 11.5 * KNOT),
                             "fast": (10.5 * KNOT, 0.6 / KNOT)})
    out = write_tuned(source, tmp_path / "tuned.yaml", tuned)
    text = out.read_text()
    for comment in ("# A test ship written in knots.", "# label", "# the slow regime",
                    "# c: tuned", "# d: tuned", "# slope in 1/kn", "# the end", "# [kn]"):
        assert comment in text
    assert _keys_in_order(text) == _keys_in_order(KNOTS_TEXT)
    assert "speed: knots" in text
    # the numbers are in knots again, untouched ones keep their spelling
    data = yaml.safe_load(text)
    assert data["regimes"][0]["membership"]["params"] == pytest.approx([0, 0, 9.0, 11.5],
                                                                       rel=1e-14)
    assert data["regimes"][1]["membership"]["params"] == pytest.approx([10.5, 0.6], rel=1e-14)
    assert "        - 0.0     # a\n        - 0.0     # b" in text
    assert "speed_range: [0.0, 20.0]" in text
    # and it loads back to the tuned model
    again = load_model(out)
    for a, b in zip(again.regimes, tuned.regimes, strict=True):
        assert_allclose(a.membership.params, b.membership.params, rtol=1e-15)
    # only the tuned lines changed
    changed = [(a, b) for a, b in zip(KNOTS_TEXT.splitlines(), text.splitlines(),
                                      strict=True) if a != b]
    assert len(changed) == 3


def test_write_tuned_adds_nodes_after_the_regime(tmp_path):
    source = write_text(tmp_path, KNOTS_TEXT, "knots.yaml")
    model = load_model(source)
    nodes = tuple(x * KNOT for x in (0.0, 4.0, 8.0, 12.0))
    regimes = (dataclasses.replace(model.regimes[0], nodes=nodes), model.regimes[1])
    tuned = dataclasses.replace(model, regimes=regimes)
    out = write_tuned(source, tmp_path / "tuned.yaml", tuned)
    text = out.read_text()
    assert "    tune: {free: [2, 3], bounds: [[6.0, 10.0], [10.0, 14.0]]}\n    nodes: [0.0, 4.0, " \
           "8.0, 12.0]\n  - name: fast" in text
    assert load_model(out).regimes[0].nodes == pytest.approx(nodes, rel=1e-15)
    # rewriting a file that already has nodes edits them in place
    out2 = write_tuned(out, tmp_path / "tuned2.yaml",
                       dataclasses.replace(tuned, regimes=(dataclasses.replace(
                           regimes[0], nodes=(0.0, 5 * KNOT, 8 * KNOT, 12 * KNOT)),
                           regimes[1])))
    assert "nodes: [0.0, 5.0, 8.0, 12.0]" in out2.read_text()


def test_write_tuned_on_the_shipped_container_ship(tmp_path):
    source = CONFIGS / "container_ship.yaml"
    model = load_model(source)
    tuned = _retuned(model, {"manoeuvring": (0.0, 0.0, 5.5, 8.25),
                             "sea": (5.25, 8.5, 17.0, 17.0)})
    out = write_tuned(source, tmp_path / "c.yaml", tuned)
    text, original = out.read_text(), source.read_text()
    assert "params: [0.0, 0.0, 5.5, 8.25]" in text
    assert "params: [5.25, 8.5, 17.0, 17.0]" in text
    assert text.replace("5.5, 8.25", "5.0, 8.0").replace("5.25, 8.5, 17.0", "5.0, 8.0, 17.0") \
        == original
    models_equal(load_model(out), tuned)


def test_write_tuned_refuses_a_different_model(tmp_path):
    source = write_text(tmp_path, KNOTS_TEXT, "knots.yaml")
    other = load_model(CONFIGS / "cybership2.yaml")
    with pytest.raises(ConfigError, match="has 2 regimes but the tuned model has 3"):
        write_tuned(source, tmp_path / "x.yaml", other)
    model = load_model(source)
    renamed = dataclasses.replace(model, regimes=(
        dataclasses.replace(model.regimes[0], name="crawl"), model.regimes[1]))
    with pytest.raises(ConfigError, match=r"key 'regimes\[0\]': is 'slow' \(trapmf\) in the "
                                          r"file but 'crawl'"):
        write_tuned(source, tmp_path / "x.yaml", renamed)
    assert not (tmp_path / "x.yaml").exists()


def test_more_config_errors(tmp_path):
    data = copy.deepcopy(BASE)
    data["regimes"].append({"name": "beyond", "membership": {"shape": "smf",
                                                             "params": [12.0, 14.0]}})
    expect_error(write(tmp_path, data), "regimes[2].membership.params",
                 r"support \[12 m/s, inf m/s\] does not overlap speed_range")
    # an integer too large for a float
    rest = {k: v for k, v in BASE.items() if k != "mass"}
    path = write_text(tmp_path, yaml.safe_dump(rest, sort_keys=False) + "mass: 1" + "0" * 400)
    expect_error(path, "mass", "must be a finite number")


def test_tune_spec_without_bounds(tmp_path):
    data = copy.deepcopy(BASE)
    data["regimes"][0]["tune"] = {"free": [3]}
    (spec,) = load(write(tmp_path, data)).tune
    assert spec.free == (3,) and spec.bounds is None


@pytest.mark.parametrize(("changes", "key", "match"), [
    ({"tolerance": 1e-9}, "tolerance", "needs more than 10000 rules"),
    ({"regimes": [{"name": "slow", "membership": {"shape": "trapmf",
                                                  "params": [0.0, 0.0, 3.0, 4.0]}},
                  {"name": "fast", "membership": {"shape": "trapmf",
                                                  "params": [6.0, 7.0, 10.0, 10.0]}}]},
     "regimes[0].membership.params", "no regime fires at u = 4 m/s"),
])
def test_model_errors_carry_their_yaml_key(tmp_path, changes, key, match):
    # SurgeModel's errors name their argument (exc.key); the config turns that into
    # the YAML key instead of guessing it from the message
    data = copy.deepcopy(BASE)
    data.update(changes)
    data.pop("manoeuvres")
    expect_error(write(tmp_path, data), key, match)


def test_unit_conversions_round_trip_exactly():
    from fuzzyship.config import _to_file, _to_si

    rng = np.random.default_rng(7)
    for value in rng.uniform(-30.0, 30.0, 2000):
        for kind in ("speed", "inverse", "none"):
            back = _to_si([_to_file(value, kind, KNOT)], [kind], KNOT)[0]
            assert abs(back - value) <= 2 * math.ulp(value)
    exact = sum(_to_si([_to_file(v, "speed", KNOT)], ["speed"], KNOT)[0] == v
                for v in rng.uniform(0.0, 30.0, 2000))
    assert exact >= 1900  # some values have no float that maps onto them exactly


def test_save_model_with_source(tmp_path):
    model = load_model(CONFIGS / "paper_example.yaml")
    path = save_model(model, tmp_path / "p.yaml", source="Mielewczyk (2013)")
    loaded = load(path)
    assert loaded.source == "Mielewczyk (2013)"
    models_equal(model, loaded.model)


def test_write_tuned_with_a_different_node_count_and_dropped_nodes(tmp_path):
    source = write_text(tmp_path, KNOTS_TEXT, "knots.yaml")
    model = load_model(source)

    def with_nodes(*knots):
        nodes = tuple(x * KNOT for x in knots)
        return dataclasses.replace(model, regimes=(
            dataclasses.replace(model.regimes[0], nodes=nodes), model.regimes[1]))

    first = write_tuned(source, tmp_path / "a.yaml", with_nodes(0, 4, 8, 12))
    five = with_nodes(0, 3, 6, 9, 12)
    second = write_tuned(first, tmp_path / "b.yaml", five)
    assert "nodes: [0.0, 3.0, 6.0, 9.0, 12.0]" in second.read_text()
    assert load_model(second).regimes[0].nodes == pytest.approx(five.regimes[0].nodes)
    with pytest.raises(ConfigError, match=r"key 'regimes\[0\].nodes': is in the file but the "
                                          "tuned model has none"):
        write_tuned(first, tmp_path / "c.yaml", model)
    block = KNOTS_TEXT.replace("    tune: {free", "    nodes:\n      - 0.0\n      - 4.0\n"
                                                  "      - 8.0\n      - 12.0\n    tune: {free")
    block_file = write_text(tmp_path, block, "block.yaml")
    text = write_tuned(block_file, tmp_path / "d.yaml", with_nodes(0, 5, 8, 12)).read_text()
    assert "      - 0.0\n      - 5.0\n      - 8.0\n      - 12.0\n" in text
    with pytest.raises(ConfigError, match="holds 4 items in block style but the tuned model "
                                          "has 5"):
        write_tuned(block_file, tmp_path / "e.yaml", five)


def test_write_tuned_adds_nodes_to_a_flow_style_regime(tmp_path):
    text = KNOTS_TEXT.replace(
        "  - name: fast\n    membership: {shape: sigmf, params: [10.0, 0.5]}   # slope in 1/kn",
        "  - {name: fast, membership: {shape: trapmf, params: [8.0, 12.0, 20.0, 20.0]}}  # flow")
    source = write_text(tmp_path, text, "flow.yaml")
    model = load_model(source)
    nodes = tuple(x * KNOT for x in (8.0, 12.0, 16.0, 20.0))
    tuned = dataclasses.replace(model, regimes=(
        model.regimes[0], dataclasses.replace(model.regimes[1], nodes=nodes)))
    out = write_tuned(source, tmp_path / "t.yaml", tuned).read_text()
    assert ("  - {name: fast, membership: {shape: trapmf, params: [8.0, 12.0, 20.0, 20.0]}, "
            "nodes: [8.0, 12.0, 16.0, 20.0]}  # flow") in out
    assert load_model(tmp_path / "t.yaml").regimes[1].nodes == pytest.approx(nodes, rel=1e-15)


@pytest.mark.parametrize("spelling", ["1.5e5", "8e2", "1.5E+5", "150000", "1_000"])
def test_numbers_as_people_write_them_are_numbers(tmp_path, spelling):
    # YAML 1.1 (PyYAML) read 1.5e5 and 8e2 as text; the files are YAML 1.2
    rest = {k: v for k, v in BASE.items() if k != "mass"}
    model = load_model(write_text(tmp_path, yaml.safe_dump(rest, sort_keys=False)
                                  + f"mass: {spelling}\n", "raw.yaml"))
    assert model.mass == float(spelling.replace("_", ""))


@pytest.mark.parametrize(("units", "factor"), [
    ({"mass": "tonne"}, 1000.0), ({"mass": "t"}, 1000.0), ({"mass": "tonnes"}, 1000.0)])
def test_common_unit_spellings(tmp_path, units, factor):
    data = copy.deepcopy(BASE)
    data["units"] = units
    assert load_model(write(tmp_path, data)).mass == pytest.approx(BASE["mass"] * factor)


@pytest.mark.parametrize(("unit", "factor"), [("kn", KNOT), ("kt", KNOT), ("km/h", 1 / 3.6),
                                                ("mph", 0.44704)])
def test_speed_unit_spellings(tmp_path, unit, factor):
    data = copy.deepcopy(BASE)
    data["units"] = {"speed": unit}
    model = load_model(write(tmp_path, data))
    assert model.speed_range[1] == pytest.approx(BASE["speed_range"][1] * factor)


# -- hull particulars and fitted files -------------------------------------------------

HOLTROP_1982 = {  # Holtrop & Mennen (1982), numerical example (docs/holtrop.md)
    "length": 205.0, "beam": 32.0, "draught_fore": 10.0, "draught_aft": 10.0,
    "displacement": 37500.0, "lcb": -0.75, "midship_coefficient": 0.98,
    "waterplane_coefficient": 0.75, "bulb_area": 20.0, "bulb_centre": 4.0,
    "transom_area": 16.0, "appendage_area": 50.0, "appendage_factor": 1.5,
    "stern_coefficient": 10.0,
}


def holtrop_config(**changes):
    data = copy.deepcopy(BASE)
    data.pop("mass")
    data["resistance"] = {"law": "holtrop", **HOLTROP_1982}
    data["added_mass"] = "estimate"
    data.pop("manoeuvres", None)
    data.update(changes)
    return data


def test_law_holtrop_is_the_hull_curve_with_its_masses(tmp_path):
    from fuzzyship.hull import HoltropMennen, surge_added_mass

    model = load_model(write(tmp_path, holtrop_config()))
    hull = HoltropMennen(**HOLTROP_1982)
    u = np.linspace(0.0, 10.0, 41)
    assert_allclose(model.curve(u), hull(u), rtol=1e-15)
    assert model.mass == pytest.approx(1025.0 * 37500.0, rel=1e-15)  # rho V by default
    assert model.added_mass == pytest.approx(surge_added_mass(37500.0, 205.0), rel=1e-15)
    # and a saved model reads back to the same curve
    again = load_model(save_model(model, tmp_path / "saved.yaml"))
    assert again.curve == model.curve and again.added_mass == model.added_mass


@MADE_UP_SHIP
def test_law_ittc57(tmp_path):
    from fuzzyship.hull import Ittc57

    data = copy.deepcopy(BASE)
    data["resistance"] = {"law": "ittc57", "length": 40.0, "wetted_surface": 500.0,
                          "form_factor": 1.2, "residuary_coefficient": 5e-4}
    model = load_model(write(tmp_path, data))
    u = np.linspace(0.0, 10.0, 11)
    ref = Ittc57(length=40.0, wetted_surface=500.0, form_factor=1.2,
                 residuary_coefficient=5e-4)
    assert_allclose(model.curve(u), ref(u), rtol=1e-15)


@pytest.mark.parametrize(("changes", "key", "match"), [
    ({"resistance": {"law": "holtrop", **HOLTROP_1982, "midship_coefficient": 1.2}},
     "resistance.midship_coefficient", r"midship_coefficient.*1\.2"),
    ({"resistance": {"law": "holtrop", **HOLTROP_1982, "beam": -32.0}}, "resistance.beam",
     r"beam.*-32\.0"),
    ({"resistance": {"law": "holtrop", **HOLTROP_1982, "revision": "1999"}},
     "resistance.revision", r"revision must be '1982' or '1984', got '1999'"),
    # a relation between several particulars is the section's
    ({"resistance": {"law": "holtrop", **HOLTROP_1982, "length": 205000.0}}, "resistance",
     r"prismatic coefficient C_P.*a dimension in mm"),
    ({"resistance": {"law": "ittc57", "length": -40.0, "wetted_surface": 500.0}},
     "resistance.length", r"length \[m\] must be > 0, got -40\.0"),
    ({"resistance": {"law": "holtrop", **HOLTROP_1982, "draught": 10.0}}, "resistance.draught",
     "unknown key 'draught'; did you mean 'draught_aft'"),
    ({"resistance": {"law": "holtrop", **HOLTROP_1982, "length": "205 m"}},
     "resistance.length", "must be a number"),
])
def test_bad_hull_particulars_are_named(tmp_path, changes, key, match):
    expect_error(write(tmp_path, holtrop_config(**changes)), key, match)


def test_added_mass_estimate_needs_particulars(tmp_path):
    data = copy.deepcopy(BASE)
    data["added_mass"] = "estimate"
    expect_error(write(tmp_path, data), "added_mass", "needs the hull particulars")
    data = copy.deepcopy(BASE)
    data.pop("mass")
    expect_error(write(tmp_path, data), "mass", "is required but missing")


KNOTS_TONNES_FILE = """\
# a trial ship, written in knots, tonnes and kN
name: trial ship   # label
units: {speed: knots, mass: tonnes, force: kN}
mass: 1.5e3        # [t] rigid body, YAML 1.2 reads this as a number
added_mass: 75.0   # [t]
resistance:
  law: power       # to be fitted
  coefficient: 0.5 # [kN/kn^2]
  exponent: 2.0
speed_range: [0.0, 20.0]   # [kn]
tolerance: 0.2             # [kn]
regimes:
  - name: slow     # manoeuvring
    membership: {shape: trapmf, params: [0.0, 0.0, 6.0, 10.0]}
  - name: fast
    membership: {shape: trapmf, params: [6.0, 10.0, 20.0, 20.0]}
# the end
"""


def test_write_fitted_keeps_comments_and_units(tmp_path):
    source = write_text(tmp_path, KNOTS_TONNES_FILE, "trial.yaml")
    before = load_model(source)
    curve = PowerLaw(0.8 * 1000.0 / KNOT**2.1, 2.1)  # 0.8 kN/kn^2.1 in SI
    # the fields of a TrialFit that write_fitted reads
    fit = types.SimpleNamespace(curve=curve, mass=1.6e6 + before.added_mass, residual=0.02,
                                runs=(None, None))
    out = write_fitted(source, tmp_path / "fitted.yaml", fit)
    text = out.read_text()
    model = load_model(out)
    assert_allclose(model.curve(np.linspace(0, 10, 11)), curve(np.linspace(0, 10, 11)),
                    rtol=1e-12)
    assert model.total_mass == pytest.approx(1.6e6 + before.added_mass, rel=1e-12)
    # in the file's own units, beside the user's untouched lines and comments
    assert "coefficient: 0.8" in text and "exponent: 2.1" in text
    assert "mass: 1600.0" in text
    for line in KNOTS_TONNES_FILE.splitlines():
        if not line.startswith(("mass:", "  law", "  coefficient", "  exponent")):
            assert line in text.splitlines(), line
    assert "fitted by fuzzyship fit" in text


def test_write_fitted_edits_the_numbers_in_place_to_their_standard_errors(tmp_path):
    # a new user's review: the fit replaced the resistance block, dropping its comments,
    # and wrote 16 digits of numbers known to 3 or 4
    source = write_text(tmp_path, KNOTS_TONNES_FILE, "trial.yaml")
    s, f, t = KNOT, 1000.0, 1000.0  # knots, kN and tonnes in SI
    coef_file, ell = 0.8123456789, 2.1000123
    curve = PowerLaw(coef_file * f / s**ell, ell)
    errors = {"coefficient": 0.0012 * f / s**ell, "exponent": 1.3e-4, "mass": 4.4 * t}
    fit = types.SimpleNamespace(curve=curve, mass=1612.345678 * t + 75.0 * t, residual=0.02,
                                runs=(None, None), standard_errors=errors)
    text = write_fitted(source, tmp_path / "fitted.yaml", fit).read_text()
    lines = text.splitlines()
    # to a hundredth of each standard error, in the file's units; comments kept
    # its unit in brackets follows the fitted exponent (the user's comment said kn^2)
    assert "  coefficient: 0.81235 # [kN/knots^2.100012]" in lines
    assert "  exponent: 2.100012" in lines
    assert "mass: 1612.35        # [t] rigid body, YAML 1.2 reads this as a number" in lines
    assert "  law: power       # to be fitted" in lines
    assert lines[lines.index("resistance:") - 1].startswith("# fitted by fuzzyship fit:")
    written = load_model(tmp_path / "fitted.yaml")
    assert written.curve.exponent == pytest.approx(2.100012, rel=1e-15)
    assert written.total_mass == pytest.approx((1612.35 + 75.0) * t, rel=1e-12)
    # fitted again, the note is replaced, not stacked
    again = write_fitted(tmp_path / "fitted.yaml", tmp_path / "again.yaml", fit).read_text()
    assert again == text
    # only a bracket that reads as the law's unit is rewritten (a hostile review: a
    # citation in brackets was taken for it)
    cited = write_text(tmp_path, KNOTS_TONNES_FILE.replace(
        "coefficient: 0.5 # [kN/kn^2]", "coefficient: 0.5 # Holtrop [3], unit [kN/kn^2]"),
        "cited.yaml")
    lines = write_fitted(cited, tmp_path / "cited_fit.yaml", fit).read_text().splitlines()
    assert "  coefficient: 0.81235 # Holtrop [3], unit [kN/knots^2.100012]" in lines
    for comment in ("# [TODO check]", "# R in [kN]"):
        other = write_text(tmp_path, KNOTS_TONNES_FILE.replace("# [kN/kn^2]", comment),
                           "other.yaml")
        lines = write_fitted(other, tmp_path / "other_fit.yaml", fit).read_text().splitlines()
        assert f"  coefficient: 0.81235 {comment}" in lines, comment
    # the file's own exponent fitted: the user's unit comment stands as it was
    square = types.SimpleNamespace(curve=PowerLaw(curve.coefficient * s**0.1000123, 2.0),
                                   mass=fit.mass, residual=0.02, runs=(None,),
                                   standard_errors={})
    kept = write_fitted(source, tmp_path / "square.yaml", square).read_text().splitlines()
    assert any(line.startswith("  coefficient: ") and line.endswith(" # [kN/kn^2]")
               for line in kept), kept
    # another law replaces the block (its comments were about the old law)
    poly = types.SimpleNamespace(curve=PolynomialResistance([10.0, 50.0]), mass=fit.mass,
                                 residual=0.02, runs=(None,), standard_errors={})
    text = write_fitted(source, tmp_path / "poly.yaml", poly).read_text()
    assert "law: polynomial  # fitted by fuzzyship fit" in text and "to be fitted" not in text


def test_a_flow_style_resistance_is_refitted(tmp_path):
    # a hostile review: a flow mapping written by one fit (a law it changed) could not be
    # fitted again: the note's edit overlapped the numbers' and the file was refused
    flow = KNOTS_TONNES_FILE.replace(
        "resistance:\n  law: power       # to be fitted\n  coefficient: 0.5 # [kN/kn^2]\n"
        "  exponent: 2.0\n", "resistance: {law: polynomial, coefficients: [0.0, 0.5]}\n")
    assert "{law: polynomial" in flow
    source = write_text(tmp_path, flow, "flow.yaml")
    fit = types.SimpleNamespace(curve=PowerLaw(0.8 * 1000.0 / KNOT**2.1, 2.1),
                                mass=1.6e6 + load_model(source).added_mass, residual=0.02,
                                runs=(None,), standard_errors={})
    once = write_fitted(source, tmp_path / "once.yaml", fit).read_text()
    assert "resistance: {law: power, coefficient: 0.8, exponent: 2.1}  # fitted by" in once
    twice = write_fitted(tmp_path / "once.yaml", tmp_path / "twice.yaml", fit).read_text()
    assert twice == once
    assert load_model(tmp_path / "twice.yaml").curve.exponent == 2.1


def test_all_problems_of_a_file_are_reported_at_once(tmp_path):
    data = copy.deepcopy(BASE)
    data["colour"] = "blue"
    data["mass"] = -5.0
    data["added_mass"] = "150 tonnes"
    data["regimes"][0]["membership"]["shape"] = "trapmff"
    data["regimes"][1]["membership"]["params"] = [1.0]
    path = write(tmp_path, data)
    with pytest.raises(ConfigError) as info:
        load_model(path)
    error = info.value
    keys = [p.key for p in error.problems]
    assert keys == ["colour", "mass", "added_mass", "regimes[0].membership.shape",
                    "regimes[1].membership.params"]
    message = str(error)
    assert message.startswith(f"file {str(path)!r}: 5 problems:")
    for fragment in ("unknown key 'colour'", "must be > 0, got -5.0",
                     "declare the unit once under 'units:'", "did you mean 'trapmf'",
                     "needs 4 parameters"):
        assert fragment in message
    assert error.key == "colour"  # the first, for code that looks at one


def test_all_problems_inside_a_section_are_reported_at_once(tmp_path):
    # a new user's review: inside propeller, uncertainty and manoeuvres the first
    # problem hid the others, manoeuvres were not checked at all while another section
    # was broken, and a broken resistance hid the regimes
    data = copy.deepcopy(BASE)
    data["resistance"]["exponent"] = -2.0
    data["regimes"][0]["membership"]["params"] = [0.0, 0.0, 5.0, 3.0]
    data["propeller"] = {"diameter": -1.0, "kt": [-0.1], "wake_fraction": 1.2,
                         "thrust_deduction": -0.1, "max_rpm": 0.0}
    data["uncertainty"] = {"mass": [2e5, 1e5], "resistance_factor": [0.0, 1.0],
                           "wake_fraction": [0.1, 0.2], "colour": [1, 2]}
    data["manoeuvres"] = [
        {"name": "a", "thrust": [1e4], "times": [0.0], "u0": 50.0, "duration": -5.0},
        {"name": "b", "thrust": [1e4], "times": [0.0], "u0": 1.0, "duration": -100.0},
        {"nam": "c", "thrust": [1e4], "times": [0.0], "u0": 1.0, "duration": 100.0},
        # needs the propeller, which is broken: reported there, not here
        {"name": "d", "rpm": [100.0], "times": [0.0], "u0": 1.0, "duration": 100.0},
    ]
    with pytest.raises(ConfigError) as info:
        load_model(write(tmp_path, data))
    keys = [p.key for p in info.value.problems]
    assert keys == [
        "resistance.exponent", "regimes[0].membership.params",
        "propeller.diameter", "propeller.kt[0]", "propeller.wake_fraction",
        "propeller.thrust_deduction", "propeller.max_rpm",
        "uncertainty.colour", "uncertainty.mass", "uncertainty.resistance_factor",
        "manoeuvres[0].duration", "manoeuvres[0].u0", "manoeuvres[1].duration",
        "manoeuvres[2].nam", "manoeuvres[2].name"]
    # a missing required key hides nothing either (a maintainer's review)
    missing = copy.deepcopy(BASE)
    missing["propeller"] = {"diameter": -1.0, "wake_fraction": 2.0}
    missing["manoeuvres"] = [{"thrust": [1.0], "u0": -3.0}]
    with pytest.raises(ConfigError) as info:
        load_model(write(tmp_path, missing, "missing.yaml"))
    assert [p.key for p in info.value.problems] == [
        "propeller.kt", "propeller.diameter", "propeller.wake_fraction", "manoeuvres[0].name",
        "manoeuvres[0].times", "manoeuvres[0].duration", "manoeuvres[0].u0"]
    # a file without those problems still loads its manoeuvres
    good = copy.deepcopy(BASE)
    good["manoeuvres"] = [data["manoeuvres"][1] | {"duration": 10.0}]
    (man,) = load(write(tmp_path, good, "good.yaml")).manoeuvres
    assert man.name == "b" and man.duration == 10.0


def test_small_slips_get_hints(tmp_path):
    # a new user's review: a number as a name, and a programme time after the end
    data = copy.deepcopy(BASE)
    data["name"] = 42
    data["manoeuvres"] = [{"name": "a", "thrust": [1e4, 2e4], "times": [0.0, 500.0],
                           "u0": 1.0, "duration": 100.0}]
    with pytest.raises(ConfigError) as info:
        load_model(write(tmp_path, data))
    messages = [str(p) for p in info.value.problems]
    assert any("key 'name': must be a non-empty string, got 42; YAML reads 42 as a int: "
               "quote it, '42'" in m for m in messages)
    assert any("key 'manoeuvres[0].times[1]': 500.0 s is after the manoeuvre's end, "
               "duration = 100.0 s" in m for m in messages)


def test_one_problem_is_reported_as_itself(tmp_path):
    data = copy.deepcopy(BASE)
    data["mass"] = -5.0
    message = expect_error(write(tmp_path, data), "mass", "must be > 0")
    assert "problems" not in message


def test_manoeuvre_with_a_true_step(tmp_path):
    data = copy.deepcopy(BASE)
    data["manoeuvres"] = [{"name": "step", "thrust": [2000.0, 2000.0, 4000.0],
                           "times": [0.0, 10.0, 10.0], "u0": 1.0, "duration": 60.0}]
    (man,) = load(write(tmp_path, data)).manoeuvres
    assert_allclose(man.programme(np.array([9.999, 10.0, 30.0])), [2000.0, 4000.0, 4000.0])
    assert man.corners == (10.0,)
    t, inputs = man.inputs(61)
    assert_allclose(inputs["thrust"](np.array([9.999, 10.0])), [2000.0, 4000.0])


def test_write_fitted_from_a_holtrop_file(tmp_path):
    # a hostile review: the power law could not be written back to a file whose
    # added_mass is 'estimate' (it needs law: holtrop), the old section's last comment
    # stayed on the new law's last line, and a refit stacked a second note
    import shutil

    source = tmp_path / "holtrop.yaml"
    shutil.copy(Path(__file__).resolve().parents[1] / "configs" / "holtrop_example.yaml", source)
    original = load_model(source)
    fit = types.SimpleNamespace(curve=PowerLaw(8230.5, 2.04648), mass=4.13e7, residual=0.04,
                                runs=(None, None), standard_errors={})
    text = write_fitted(source, tmp_path / "fitted.yaml", fit).read_text()
    written = load_model(tmp_path / "fitted.yaml")
    assert written.added_mass == pytest.approx(original.added_mass, rel=1e-15)
    assert "added_mass: 2766720.918225081  # estimated from the hull particulars" in text
    assert "  exponent: 2.04648\n" in text and "# C_stern [-]: U-shaped" not in text
    assert text.count("# fitted by fuzzyship fit") == 1 and "standard errors" not in text
    again = write_fitted(tmp_path / "fitted.yaml", tmp_path / "again.yaml", fit).read_text()
    assert again == text


def test_a_broken_holtrop_section_brings_no_follow_on_errors(tmp_path):
    # a hostile review: a bad beam also made added_mass: estimate "need the hull
    # particulars", and an exponent of 1200 in knots was a ZeroDivisionError
    text = (Path(__file__).resolve().parents[1] / "configs" / "holtrop_example.yaml").read_text()
    text = re.sub(r"beam: 32.0", "beam: wide", text)
    with pytest.raises(ConfigError) as info:
        load_model(write_text(tmp_path, text, "h.yaml"))
    assert [p.key for p in info.value.problems] == ["resistance.beam"]
    # a naval architect's review: every bad particular at its own key, all at once
    text = re.sub(r"stern_coefficient: 10.0", "stern_coefficient: 100.0", text)
    text = re.sub(r"bulb_area: 20.0", "bulb_area: -20.0", text)
    with pytest.raises(ConfigError) as info:
        load_model(write_text(tmp_path, text, "h.yaml"))
    assert [p.key for p in info.value.problems] == [
        "resistance.beam", "resistance.bulb_area", "resistance.stern_coefficient"]
    assert "got 'wide'" in str(info.value) and "must be >= 0, got -20.0" in str(info.value)
    data = copy.deepcopy(BASE)
    data["units"] = {"speed": "knots"}
    data["resistance"] = {"law": "power", "coefficient": 1.0, "exponent": 1200}
    expect_error(write(tmp_path, data), "resistance.exponent", "1200 is too large: the "
                 r"coefficient's conversion to SI, \(speed unit\)\*\*exponent")


def test_model_errors_name_every_unit_the_file_changes(tmp_path):
    # a units review: a tonnes file's uncertain mass written in kg was said to be in kg,
    # with a note about speeds only and a hint the wrong way round
    data = copy.deepcopy(BASE)
    data["units"] = {"speed": "knots", "mass": "tonnes"}
    data["mass"] = data["mass"] / 1000.0
    data.pop("added_mass", None)
    data["uncertainty"] = {"mass": [0.95 * data["mass"] * 1000.0, 1.05 * data["mass"] * 1000.0]}
    message = expect_error(write(tmp_path, data), "uncertainty.mass", "times larger")
    assert ("check the units of the interval and of the mass itself (the mass in tonnes "
            "given as kg, or the interval in kg under a file's units: {mass: tonnes}?)"
            ) in message
    assert "(speeds and masses in this message are in m/s and kg; the file uses knots and " \
           "tonnes)" in message


def test_a_fitted_number_far_below_its_error_is_written_short():
    # a units review: a polynomial coefficient of 1.8e-14 with an error of 142 was
    # written with all 17 digits, against the note's "a hundredth of their errors"
    from fuzzyship.config import _to_error

    assert _to_error(1.8355553638654565e-14, 142.0) == "1.8e-14"
    assert _to_error(6637.59123, 14.1) == "6637.6"  # to a hundredth of the error
    assert _to_error(-0.0123456, 1.0) == "-0.01"
