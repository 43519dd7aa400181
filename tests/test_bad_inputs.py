"""A catalogue of bad inputs: every one is refused with an error a user can act on.

Each row of the two tables below is one kind of bad input, to the Python API
(:data:`API_CASES`) or in a YAML config (:data:`CONFIG_CASES`). For each, the test
checks the exception type (a :class:`ValueError` subclass: ``ParameterError``,
``DomainError`` or ``ConfigError``) and that the message names the argument or key and
the bad value; config errors must also name the file and the key path (style.md, item
6: "name the field, the bad value and the allowed range"). ``pytest -v`` lists the
case ids, so the count is visible.

The last part checks the other side: valid inputs at the edges of what is allowed
(speeds exactly at the range ends, zero thrust, a start on the boundary, a very small
tolerance) give results free of NaN and inf.
"""

from __future__ import annotations

import copy
import math
import re
import warnings
from functools import cache
from pathlib import Path

import numpy as np
import pytest
import yaml

import fuzzyship as fs
from fuzzyship import (
    ConfigError,
    DomainError,
    FreeParameters,
    Membership,
    ParameterError,
    PowerLaw,
    Propeller,
    Regime,
    SurgeModel,
    TabulatedResistance,
    linearize,
)

SRC = Path(__file__).resolve().parents[1] / "src" / "fuzzyship"
CONFIGS = Path(__file__).resolve().parents[1] / "configs"
NAN, INF = math.nan, math.inf


def all_of(*fragments: str) -> str:
    """A ``match=`` pattern that requires every fragment, literally, in any order."""
    return "(?s)" + "".join(f"(?=.*{re.escape(f)})" for f in fragments)


# -- small, fast models for the API cases ----------------------------------------------

CURVE = PowerLaw(100.0, 2.0)  # [N] R = 100 u^2
RANGE = (0.0, 10.0)  # [m/s]
TWO_REGIMES = {
    "low": Membership("trapmf", (0.0, 0.0, 4.0, 6.0)),
    "high": Membership("trapmf", (4.0, 6.0, 10.0, 10.0)),
}


def small(**overrides) -> SurgeModel:
    """A 1000 kg ship with R = 100 u^2 on [0, 10] m/s, changed by ``overrides``."""
    kwargs = dict(mass=1000.0, curve=CURVE, speed_range=RANGE, tolerance=0.05,
                  regimes=TWO_REGIMES)
    kwargs.update(overrides)
    return SurgeModel(**kwargs)


@cache
def ship() -> SurgeModel:
    return small()


@cache
def container() -> SurgeModel:
    """The Son & Nomoto container ship, with its propeller."""
    return fs.load_model(CONFIGS / "container_ship.yaml")


T2 = np.array([0.0, 1.0])  # [s] the shortest valid output times


def _simulate(**kwargs):
    kwargs.setdefault("t", T2)
    kwargs.setdefault("u0", 1.0)
    return ship().simulate(**kwargs)


# (id, call, exception type, fragments the message must contain)
API_CASES = [
    # -- wrong types -------------------------------------------------------------------
    ("mass-string", lambda: small(mass="1e6"), ParameterError, ["mass", "'1e6'", "str"]),
    ("mass-list", lambda: small(mass=[1000.0]), ParameterError, ["mass", "[1000.0]", "list"]),
    ("mass-bool", lambda: small(mass=True), ParameterError, ["mass", "True", "bool"]),
    ("exponent-string", lambda: PowerLaw(1.0, "2"), ParameterError, ["exponent", "'2'"]),
    ("curve-string", lambda: small(curve="quadratic"), ParameterError, ["curve", "'quadratic'"]),
    ("param-string", lambda: Membership("trimf", (0.0, "1", 2.0)), ParameterError,
     ["trimf", "parameter b", "'1'"]),
    ("thrust-string", lambda: _simulate(thrust="full ahead"), ParameterError,
     ["thrust", "'full ahead'"]),
    ("regime-not-membership", lambda: Regime("a", ("trimf", (0, 1, 2))), ParameterError,
     ["regime 'a'", "membership", "('trimf', (0, 1, 2))"]),
    # -- NaN and inf -------------------------------------------------------------------
    ("mass-nan", lambda: small(mass=NAN), ParameterError, ["mass", "finite", "nan"]),
    ("mass-inf", lambda: small(mass=INF), ParameterError, ["mass", "finite", "inf"]),
    ("tolerance-nan", lambda: small(tolerance=NAN), ParameterError, ["tolerance", "nan"]),
    ("speed-range-inf", lambda: small(speed_range=(0.0, INF)), ParameterError,
     ["speed_range[1]", "finite", "inf"]),
    ("exponent-nan", lambda: PowerLaw(1.0, NAN), ParameterError, ["exponent", "nan"]),
    ("param-nan", lambda: Membership("trimf", (0.0, NAN, 2.0)), ParameterError,
     ["trimf", "parameter b", "finite", "nan"]),
    ("u-a-nan", lambda: linearize(CURVE, NAN, 2.0), ParameterError, ["u_a", "finite", "nan"]),
    ("thrust-nan", lambda: _simulate(thrust=NAN), ParameterError, ["thrust", "finite", "nan"]),
    ("thrust-inf-sample", lambda: _simulate(thrust=[0.0, INF]), ParameterError,
     ["thrust", "finite", "inf"]),
    ("t-nan", lambda: _simulate(thrust=1.0, t=[0.0, NAN]), ParameterError,
     ["t must be finite", "nan"]),
    ("u0-nan", lambda: _simulate(thrust=1.0, u0=NAN), ParameterError,
     ["u0", "finite", "nan"]),
    ("u-nan-resistance", lambda: ship().resistance(NAN), ParameterError,
     ["u must be finite", "nan"]),
    ("equilibrium-thrust-nan", lambda: ship().equilibrium_speed(NAN), ParameterError,
     ["thrust", "finite", "nan"]),
    ("dt-nan", lambda: ship().step(1.0, 1.0, NAN), ParameterError, ["dt", "finite", "nan"]),
    ("dt-inf-array", lambda: ship().step(np.array([1.0]), 1.0, INF), ParameterError,
     ["dt", "finite", "inf"]),
    # -- out-of-range numbers ----------------------------------------------------------
    ("mass-negative", lambda: small(mass=-5.0), ParameterError, ["mass", "> 0", "-5.0"]),
    ("mass-zero", lambda: small(mass=0.0), ParameterError, ["mass", "> 0", "0.0"]),
    ("added-mass-negative", lambda: small(added_mass=-1.0), ParameterError,
     ["added_mass", ">= 0", "-1.0"]),
    ("tolerance-zero", lambda: small(tolerance=0.0), ParameterError,
     ["tolerance", "> 0", "0.0"]),
    ("tolerance-negative", lambda: small(tolerance=-0.1), ParameterError,
     ["tolerance", "> 0", "-0.1"]),
    ("partition-tolerance-zero", lambda: fs.partition(CURVE, 0.0, 1.0, 0.0), ParameterError,
     ["tolerance", "> 0", "0.0"]),
    ("exponent-zero", lambda: PowerLaw(1.0, 0.0), ParameterError, ["exponent", "> 0", "0.0"]),
    ("exponent-negative", lambda: PowerLaw(1.0, -2.0), ParameterError,
     ["exponent", "> 0", "-2.0"]),
    ("coefficient-zero", lambda: PowerLaw(0.0, 2.0), ParameterError,
     ["coefficient", "> 0", "0.0"]),
    ("coefficient-negative", lambda: PowerLaw(-3.0, 2.0), ParameterError,
     ["coefficient", "> 0", "-3.0"]),
    ("polynomial-negative", lambda: fs.PolynomialResistance((1.0, -1.0)), ParameterError,
     ["coefficients", ">= 0", "[1.0, -1.0]"]),
    ("speed-range-reversed", lambda: small(speed_range=(10.0, 0.0)), ParameterError,
     ["speed_range", "low < high", "(10.0, 0.0)"]),
    ("speed-range-three", lambda: small(speed_range=(0.0, 5.0, 10.0)), ParameterError,
     ["speed_range", "pair", "(0.0, 5.0, 10.0)"]),
    ("linearize-reversed", lambda: linearize(CURVE, 2.0, 1.0), ParameterError,
     ["u_a must be < u_b", "u_a=2.0", "u_b=1.0"]),
    ("linearize-empty", lambda: linearize(CURVE, 2.0, 2.0), ParameterError,
     ["u_a must be < u_b", "u_a=2.0", "u_b=2.0"]),
    ("linearize-underflow", lambda: linearize(CURVE, 0.0, 1e-200), ParameterError,
     ["secant slope", "[0.0, 1e-200]", "0.0 N s/m"]),
    ("linearize-overflow", lambda: linearize(CURVE, 0.0, 1e200), ParameterError,
     ["secant slope", "[0.0, 1e+200]", "inf N s/m"]),
    ("diameter-negative", lambda: Propeller(diameter=-1.0, kt=(0.5,)), ParameterError,
     ["diameter", "> 0", "-1.0"]),
    ("wake-fraction-one", lambda: Propeller(diameter=1.0, kt=(0.5,), wake_fraction=1.0),
     ParameterError, ["wake_fraction", "[0, 1)", "1.0"]),
    ("bollard-kt-negative", lambda: Propeller(diameter=1.0, kt=(-0.5,)), ParameterError,
     ["kt[0]", "> 0", "-0.5"]),
    # -- memberships -------------------------------------------------------------------
    ("unsorted-trapmf", lambda: Membership("trapmf", (0.0, 5.0, 3.0, 8.0)), ParameterError,
     ["trapmf", "a <= b <= c <= d", "b = 5.0 > c = 3.0"]),
    ("zero-width-trimf", lambda: Membership("trimf", (2.0, 2.0, 2.0)), ParameterError,
     ["trimf", "zero width", "a = c = 2.0"]),
    ("zero-width-trapmf", lambda: Membership("trapmf", (3.0, 3.0, 3.0, 3.0)), ParameterError,
     ["trapmf", "zero width", "a = d = 3.0"]),
    ("step-smf", lambda: Membership("smf", (3.0, 3.0)), ParameterError,
     ["smf", "a < b", "a = 3.0 == b = 3.0"]),
    ("gaussmf-sigma-zero", lambda: Membership("gaussmf", (3.0, 0.0)), ParameterError,
     ["gaussmf", "sigma", "> 0", "0.0"]),
    ("unknown-shape", lambda: Membership("trapezoid", (0, 1, 2, 3)), ParameterError,
     ["unknown membership shape 'trapezoid'", "did you mean 'trapmf'?"]),
    ("param-count", lambda: Membership("trimf", (0.0, 1.0)), ParameterError,
     ["trimf expects 3 values", "got 2", "[0.0, 1.0]"]),
    ("membership-dict-typo", lambda: Membership.from_dict({"shape": "trimf", "parms": [0, 1]}),
     ParameterError, ["missing 'params'", "unknown 'parms'"]),
    # -- regimes -----------------------------------------------------------------------
    ("gap-no-rule-fires", lambda: small(regimes={
        "low": Membership("trapmf", (0.0, 0.0, 3.0, 4.0)),
        "high": Membership("trapmf", (6.0, 7.0, 10.0, 10.0))}), ParameterError,
     ["no regime fires at u = 4.0 m/s", "['low', 'high']", "'low' (regimes[0]) ends at 4.0",
      "speed_range [0.0 m/s, 10.0 m/s]"]),
    ("support-outside-range", lambda: small(regimes={
        "low": Membership("trapmf", (0.0, 0.0, 4.0, 6.0)),
        "high": Membership("trapmf", (4.0, 6.0, 12.0, 12.0))}), ParameterError,
     ["regime 'high'", "support [4.0, 12.0]", "leaves speed_range [0.0, 10.0]"]),
    ("no-regimes", lambda: small(regimes={}), ParameterError, ["regimes", "at least one"]),
    ("regime-name-empty", lambda: Regime("", TWO_REGIMES["low"]), ParameterError,
     ["regime name", "''"]),
    ("nodes-unsorted", lambda: Regime("a", TWO_REGIMES["low"], nodes=(0.0, 2.0, 1.0)),
     ParameterError, ["regime 'a'", "nodes", "[0.0, 2.0, 1.0]"]),
    # -- resistance tables -------------------------------------------------------------
    ("table-speed-not-monotone", lambda: TabulatedResistance([0, 2, 1, 3], [0, 1, 2, 3]),
     ParameterError, ["speed must be strictly increasing", "speed[2] = 1.0"]),
    ("table-force-not-monotone", lambda: TabulatedResistance([0, 1, 2, 3], [0, 2, 1, 3]),
     ParameterError, ["force must be strictly increasing", "force[2] = 1.0"]),
    ("table-too-short", lambda: TabulatedResistance([0, 1], [0, 2]), ParameterError,
     ["at least 3 points", "got 2", "[0.0, 1.0]"]),
    ("table-length-mismatch", lambda: TabulatedResistance([0, 1, 2], [0, 2]), ParameterError,
     ["equal length", "(3,)", "(2,)"]),
    ("table-outside", lambda: TabulatedResistance([0, 1, 2], [0, 1, 4])(3.0), DomainError,
     ["speed 3.0 m/s", "outside the table's range [0.0, 2.0]"]),
    # -- simulate ----------------------------------------------------------------------
    ("thrust-callable-nan", lambda: _simulate(thrust=lambda t, u: NAN), ParameterError,
     ["thrust callable", "non-finite", "nan"]),
    ("thrust-callable-shape", lambda: _simulate(thrust=lambda t, u: np.ones(3)),
     ParameterError, ["thrust callable returned shape (3,)", "shape ()"]),
    ("thrust-wrong-length", lambda: _simulate(thrust=np.ones(3)), ParameterError,
     ["thrust", "shape (2,) like t", "got shape (3,)"]),
    ("thrust-batch-shape", lambda: _simulate(thrust=np.ones(3), u0=[1.0, 2.0]),
     ParameterError, ["thrust for u0 of shape (2,)", "got shape (3,)"]),
    ("thrust-missing", lambda: _simulate(), ParameterError, ["give thrust"]),
    ("t-not-increasing", lambda: _simulate(thrust=1.0, t=[0.0, 2.0, 1.0]), ParameterError,
     ["t must be strictly increasing", "t[2] = 1.0 follows t[1] = 2.0"]),
    ("t-repeated", lambda: _simulate(thrust=1.0, t=[0.0, 1.0, 1.0]), ParameterError,
     ["t must be strictly increasing", "t[2] = 1.0 follows t[1] = 1.0"]),
    ("t-one-point", lambda: _simulate(thrust=1.0, t=[0.0]), ParameterError,
     ["at least 2 times", "shape (1,)"]),
    ("t-missing", lambda: _simulate(thrust=1.0, t=None), ParameterError, ["t is required"]),
    ("u0-above-range", lambda: _simulate(thrust=1.0, u0=12.0), DomainError,
     ["u0 = 12.0 m/s", "speed_range [0.0, 10.0]"]),
    ("u0-below-range", lambda: _simulate(thrust=1.0, u0=[1.0, -0.5]), DomainError,
     ["u0 = -0.5 m/s", "speed_range [0.0, 10.0]"]),
    ("u0-2d", lambda: _simulate(thrust=1.0, u0=np.ones((2, 2))), ParameterError,
     ["u0", "1-D", "shape (2, 2)"]),
    ("u0-missing", lambda: _simulate(thrust=1.0, u0=None), ParameterError, ["u0 is required"]),
    ("shaft-speed-without-propeller", lambda: _simulate(shaft_speed=1.5), ParameterError,
     ["model 'ship' has no propeller", "shaft speed"]),
    ("thrust-and-shaft-speed", lambda: container().simulate(1e5, T2, 1.0, shaft_speed=1.5),
     ParameterError, ["either thrust [N] or shaft_speed [rev/s], not both"]),
    ("shaft-speed-above-max", lambda: container().simulate(t=T2, u0=1.0, shaft_speed=200 / 60),
     DomainError, ["shaft speed", "exceeds max_shaft_speed", "rev/s", "rpm"]),
    ("on-exit-unknown", lambda: _simulate(thrust=1.0, on_exit="ignore"), ParameterError,
     ["on_exit", "'ignore'"]),
    ("rtol-too-loose", lambda: _simulate(thrust=1.0, rtol=0.1), ParameterError,
     ["rtol", "[1e-13, 1e-3]", "0.1"]),
    # -- model methods -----------------------------------------------------------------
    ("equilibrium-unreachable", lambda: ship().equilibrium_speed(1e9), DomainError,
     ["thrust 1000000000.0 N", "no steady speed", "speed_range [0.0, 10.0]"]),
    ("equilibrium-negative", lambda: ship().equilibrium_speed(-1.0), DomainError,
     ["thrust -1.0 N", "no steady speed"]),
    ("step-dt-zero", lambda: ship().step(1.0, 1.0, 0.0), ParameterError,
     ["dt", "> 0", "0.0"]),
    ("step-dt-negative-array", lambda: ship().step(np.array([1.0]), 1.0, -1.0),
     ParameterError, ["dt", "> 0", "-1.0"]),
    ("step-u-outside", lambda: ship().step(11.0, 1.0, 1.0), DomainError,
     ["u = 11.0 m/s", "speed_range [0.0, 10.0]"]),
    ("resistance-outside", lambda: ship().resistance(10.5), DomainError,
     ["u = 10.5 m/s", "outside", "speed_range [0.0, 10.0]"]),
    ("resistance-bounds-outside", lambda: ship().resistance_bounds(np.array([1.0, -1.0])),
     DomainError, ["u = -1.0 m/s", "outside"]),
    ("derivative-outside", lambda: ship().derivative(0.0, 11.0, 1.0), DomainError,
     ["u = 11.0 m/s", "outside"]),
    ("thrust-for-speed-outside", lambda: ship().thrust_for_speed(12.0), DomainError,
     ["u = 12.0 m/s", "outside"]),
    ("jacobian-u0-outside", lambda: ship().jacobian(12.0), DomainError,
     ["u0 = 12.0 m/s", "outside"]),
    ("unknown-line", lambda: ship().derivative(0.0, 1.0, 1.0, line="middle"), ParameterError,
     ["line must be one of", "'middle'"]),
    ("unknown-regime-nodes", lambda: ship().regime_nodes("cruise"), ParameterError,
     ["no regime 'cruise'", "['low', 'high']"]),
    ("band-before-t0", lambda: ship().band([0.0, 1.0], t0=5.0), ParameterError,
     ["t must be >= t0 = 5.0", "min(t) = 0.0"]),
    ("band-above-outside", lambda: ship().band_above(11.0), DomainError,
     ["u = 11.0 m/s", "outside", "speed_range [0.0, 10.0]"]),
    ("band-above-current-without-astern",
     lambda: ship().band_above(0.2, {"current": (-0.5, 0.5)}), ParameterError,
     ["current = [-0.5, 0.5] m/s", "no astern range"]),
    # -- numbers given as text: numpy would parse them, a mistake upstream --------------
    ("thrust-as-text", lambda: ship().simulate("1e6", [0.0, 1.0], 1.0), ParameterError,
     ["thrust must be a real number or array of numbers", "'1e6'"]),
    ("u0-as-text", lambda: ship().simulate(100.0, [0.0, 1.0], "5"), ParameterError,
     ["u0 must be a real number", "'5'"]),
    ("step-u-as-text", lambda: ship().step("5", 100.0, 1.0), ParameterError,
     ["u must be a real number", "'5'"]),
    ("thrusts-as-text", lambda: ship().simulate(["1e2", "2e2"], [0.0, 1.0], [1.0, 2.0]),
     ParameterError, ["thrust must be a real number", "['1e2', '2e2']"]),
    ("thrusts-as-object-text", lambda: ship().simulate(np.array(["1e2", 2.0], dtype=object),
                                                       [0.0, 1.0], [1.0, 2.0]),
     ParameterError, ["thrust must be a real number"]),
    ("thrusts-with-none", lambda: ship().simulate([1e2, None], [0.0, 1.0], [1.0, 2.0]),
     ParameterError, ["thrust must be a real number", "None"]),
    ("thrust-nan-scalar", lambda: ship().simulate(math.nan, [0.0, 1.0], 1.0), ParameterError,
     ["thrust must be finite, got nan"]),
    ("uncertainty-typo", lambda: fs.Uncertainty(mas=(1.0, 2.0)), ParameterError,
     ["unknown Uncertainty key 'mas'", "did you mean 'mass'"]),
    # -- configs come from files --------------------------------------------------------
    ("load-model-dict", lambda: fs.load_model({"mass": 1.0}), ParameterError,
     ["read from a YAML file", "model_from_dict"]),
    ("load-model-number", lambda: fs.load_model(3), ParameterError,
     ["config path must be a str or path-like", "got 3 of type int"]),
    # -- tune --------------------------------------------------------------------------
    ("tune-unknown-objective", lambda: fs.tune(ship(), "comfort"), ParameterError,
     ["objective must be one of", "'comfort'"]),
    ("tune-unknown-regime", lambda: fs.tune(ship(), free=[FreeParameters("cruise", (0,))]),
     ParameterError, ["regime 'cruise'", "['low', 'high']"]),
    ("tune-index-outside", lambda: fs.tune(ship(), free=[FreeParameters("low", (7,))]),
     ParameterError, ["regime 'low'", "free index 7", "0..3"]),
    ("tune-maxiter-zero", lambda: fs.tune(ship(), maxiter=0), ParameterError,
     ["maxiter", ">= 1", "0"]),
]


@pytest.mark.parametrize(("call", "error", "fragments"),
                         [pytest.param(c, e, f, id=i) for i, c, e, f in API_CASES])
def test_bad_api_input_is_refused_clearly(call, error, fragments):
    with pytest.raises(error, match=all_of(*fragments)) as info:
        call()
    assert isinstance(info.value, ValueError), "every fuzzyship error is a ValueError"
    assert isinstance(info.value, fs.FuzzyshipError)


# -- configs ---------------------------------------------------------------------------

BASE = {
    "name": "test ship",
    "mass": 1000.0,
    "added_mass": 100.0,
    "resistance": {"law": "power", "coefficient": 100.0, "exponent": 2.0},
    "speed_range": [0.0, 10.0],
    "tolerance": 0.05,
    "regimes": [
        {"name": "low", "membership": {"shape": "trapmf", "params": [0.0, 0.0, 4.0, 6.0]}},
        {"name": "high", "membership": {"shape": "trapmf", "params": [4.0, 6.0, 10.0, 10.0]}},
    ],
    "propeller": {"diameter": 1.0, "kt": [0.5, -0.4], "max_rpm": 300.0},
}
_DELETE = object()


def dump(data) -> str:
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None)


def edit(*changes) -> str:
    """BASE as YAML text with ``(path, value)`` changes; ``_DELETE`` removes a key."""
    data = copy.deepcopy(BASE)
    for path, value in changes:
        node = data
        for k in path[:-1]:
            node = node[k]
        if value is _DELETE:
            del node[path[-1]]
        else:
            node[path[-1]] = value
    return dump(data)


def replace(old: str, new: str, text: str | None = None) -> str:
    """BASE as YAML text with one literal text replacement (for what dicts cannot say)."""
    text = dump(BASE) if text is None else text
    assert text.count(old) == 1, f"{old!r} must occur once in the base text"
    return text.replace(old, new)


MANOEUVRE = {"name": "go", "rpm": [100.0], "times": [0.0], "u0": 0.0, "duration": 60.0}
GAP = [
    {"name": "low", "membership": {"shape": "trapmf", "params": [0.0, 0.0, 3.0, 4.0]}},
    {"name": "high", "membership": {"shape": "trapmf", "params": [6.0, 7.0, 10.0, 10.0]}},
]

# (id, YAML text, key path or None for the whole file, fragments of the message)
CONFIG_CASES = [
    ("unknown-key", replace("tolerance: 0.05", "tolerence: 0.05"), "tolerence",
     ["unknown key 'tolerence'", "did you mean 'tolerance'?"]),
    ("unknown-nested-key", edit((("regimes", 0, "membrship"), {"shape": "trimf"})),
     "regimes[0].membrship", ["unknown key 'membrship'", "did you mean 'membership'?"]),
    ("duplicate-key", dump(BASE) + "mass: 2000.0\n", "mass",
     ["is given twice", "at line", "again at line"]),
    ("duplicate-nested-key", replace("exponent: 2.0", "exponent: 2.0, exponent: 3.0"),
     "resistance.exponent", ["is given twice"]),
    ("invalid-yaml", replace("speed_range: [0.0, 10.0]", "speed_range: [0.0, 10.0"), None,
     ["is not valid YAML at line", "column"]),
    ("tab-indentation", replace("\n  diameter: 1.0", "\n\tdiameter: 1.0"), None,
     ["is not valid YAML at line"]),
    ("missing-required-key", edit((("tolerance",), _DELETE)), "tolerance",
     ["is required but missing"]),
    ("missing-law", edit((("resistance", "law"), _DELETE)), "resistance.law",
     ["is required but missing", "power"]),
    ("empty-file", "", None, ["is empty", "mass"]),
    ("top-level-list", "- mass: 1.0\n", None, ["must hold a mapping", "list"]),
    ("bad-speed-unit", edit((("units",), {"speed": "furlongs"})), "units.speed",
     ["unknown unit 'furlongs'", "m/s, knots, kn"]),
    ("bad-mass-unit", edit((("units",), {"mass": "lbs"})), "units.mass",
     ["unknown unit 'lbs'", "kg, tonnes, tonne, t"]),
    ("unknown-unit-quantity", edit((("units",), {"length": "m"})), "units.length",
     ["unknown key 'length'"]),
    ("mass-string", edit((("mass",), "heavy")), "mass", ["must be a number", "'heavy'", "str"]),
    ("mass-quoted", replace("mass: 1000.0", "mass: '1e6'"), "mass",
     ["must be a number", "'1e6'", "quoted", "write 1e6 without quotes"]),
    ("mass-list", edit((("mass",), [1000.0])), "mass", ["must be a number", "[1000.0]"]),
    ("mass-bool", edit((("mass",), True)), "mass", ["must be a number", "True", "bool"]),
    ("mass-yaml-nan", replace("mass: 1000.0", "mass: .nan"), "mass",
     ["must be a finite number", "nan"]),
    ("mass-yaml-inf", replace("mass: 1000.0", "mass: .inf"), "mass",
     ["must be a finite number", "inf"]),
    ("speed-range-yaml-inf", replace("speed_range: [0.0, 10.0]", "speed_range: [0.0, .inf]"),
     "speed_range[1]", ["must be a finite number", "inf"]),
    ("mass-negative", edit((("mass",), -5.0)), "mass", ["must be > 0", "-5.0"]),
    ("added-mass-negative", edit((("added_mass",), -1.0)), "added_mass",
     ["must be >= 0", "-1.0"]),
    ("tolerance-zero", edit((("tolerance",), 0.0)), "tolerance", ["must be > 0", "0.0"]),
    ("tolerance-negative", edit((("tolerance",), -0.05)), "tolerance", ["must be > 0", "-0.05"]),
    ("exponent-zero", edit((("resistance", "exponent"), 0.0)), "resistance.exponent",
     ["must be > 0", "0.0"]),
    ("exponent-negative", edit((("resistance", "exponent"), -1.0)), "resistance.exponent",
     ["must be > 0", "-1.0"]),
    ("coefficient-zero", edit((("resistance", "coefficient"), 0.0)),
     "resistance.coefficient", ["must be > 0", "0.0"]),
    ("coefficient-negative", edit((("resistance", "coefficient"), -100.0)),
     "resistance.coefficient", ["must be > 0", "-100.0"]),
    ("unknown-law", edit((("resistance", "law"), "cubic")), "resistance.law",
     ["unknown law 'cubic'", "power, table, polynomial"]),
    ("table-not-monotone", edit((("resistance",), {
        "law": "table", "speed": [0.0, 5.0, 4.0, 10.0], "force": [0.0, 1.0, 2.0, 3.0]})),
     "resistance.speed[2]", ["must increase strictly", "4.0 follows", "5.0"]),
    ("table-force-not-monotone", edit((("resistance",), {
        "law": "table", "speed": [0.0, 5.0, 10.0], "force": [0.0, 2.0, 1.0]})),
     "resistance.force[2]", ["increase strictly with speed", "1.0 follows", "2.0"]),
    ("table-too-short", edit((("resistance",), {
        "law": "table", "speed": [0.0, 10.0], "force": [0.0, 1.0]})),
     "resistance.speed", ["at least 3 numbers", "got 2", "[0.0, 10.0]"]),
    ("speed-range-reversed", edit((("speed_range",), [10.0, 0.0])), "speed_range",
     ["low < high", "[10.0, 0.0]"]),
    ("speed-range-one-number", edit((("speed_range",), [10.0])), "speed_range",
     ["exactly 2 numbers", "got 1"]),
    ("unsorted-params", edit((("regimes", 0, "membership", "params"), [0.0, 5.0, 4.0, 6.0])),
     "regimes[0].membership.params", ["a <= b <= c <= d", "b = 5.0 > c = 4.0"]),
    ("zero-width-params", edit((("regimes", 0, "membership"),
                                {"shape": "trimf", "params": [3.0, 3.0, 3.0]})),
     "regimes[0].membership.params", ["zero width", "a = c = 3.0"]),
    ("params-nan", replace("[0.0, 0.0, 4.0, 6.0]", "[0.0, 0.0, .nan, 6.0]"),
     "regimes[0].membership.params[2]", ["must be a finite number", "nan"]),
    ("unknown-shape", edit((("regimes", 0, "membership", "shape"), "trapezoid")),
     "regimes[0].membership.shape", ["unknown shape 'trapezoid'", "did you mean 'trapmf'?"]),
    ("gap-no-regime-fires", edit((("regimes",), GAP)), "regimes[0].membership.params",
     ["no regime fires at u = 4", "'low' (regimes[0]) ends at 4", "'high' (regimes[1]) starts"]),
    ("support-outside-range", edit((("regimes", 1, "membership", "params"),
                                    [4.0, 6.0, 12.0, 12.0])),
     "regimes[1].membership.params", ["support [4 m/s, 12 m/s]", "leaves speed_range"]),
    ("duplicate-regime-name", edit((("regimes", 1, "name"), "low")), "regimes[1].name",
     ["'low' is already the name of regimes[0]"]),
    ("bollard-kt-zero", edit((("propeller", "kt"), [0.0, -0.4])), "propeller.kt[0]",
     ["must be > 0", "0.0"]),
    ("rpm-without-propeller", edit((("propeller",), _DELETE), (("manoeuvres",), [MANOEUVRE])),
     "manoeuvres[0].rpm", ["needs a 'propeller' section"]),
    ("thrust-and-rpm", edit((("manoeuvres",), [{**MANOEUVRE, "thrust": [1.0]}])),
     "manoeuvres[0]", ["exactly one of 'thrust'", "'rpm'"]),
    ("manoeuvre-u0-outside", edit((("manoeuvres",), [{**MANOEUVRE, "u0": 12.0}])),
     "manoeuvres[0].u0", ["12.0 is outside speed_range"]),
    ("manoeuvre-times-not-increasing", edit((("manoeuvres",), [
        {**MANOEUVRE, "rpm": [100.0, 120.0], "times": [10.0, 5.0]}])),
     "manoeuvres[0].times[1]", ["must not decrease", "5.0 follows"]),
    ("uncertainty-unknown-key", edit((("uncertainty",), {"resistance_factr": [0.9, 1.1]})),
     "uncertainty.resistance_factr",
     ["unknown key 'resistance_factr'", "did you mean 'resistance_factor'?"]),
    ("uncertainty-inverted", edit((("uncertainty",), {"resistance_factor": [1.15, 0.9]})),
     "uncertainty.resistance_factor", ["low <= high", "[1.15, 0.9]"]),
    ("uncertainty-factor-zero", edit((("uncertainty",), {"resistance_factor": [0.0, 1.1]})),
     "uncertainty.resistance_factor", ["must be > 0 at both ends", "[0.0, 1.1]"]),
    ("uncertainty-mass-negative", edit((("uncertainty",), {"mass": [-10.0, 1200.0]})),
     "uncertainty.mass", ["must be > 0 at both ends", "total mass", "[-10.0, 1200.0]"]),
    ("uncertainty-current-without-astern", edit((("uncertainty",), {"current": [-0.5, 0.5]})),
     "uncertainty.current", ["[-0.5, 0.5]", "speed_range starts at 0 m/s", "no astern range"]),
    ("uncertainty-wake-without-propeller", edit((("propeller",), _DELETE),
                                                (("uncertainty",), {"wake_fraction": [0.1, 0.2]})),
     "uncertainty.wake_fraction", ["needs a 'propeller' section"]),
    ("uncertainty-one-number", edit((("uncertainty",), {"mass": [1000.0]})), "uncertainty.mass",
     ["interval [low, high] [kg]", "exactly 2 numbers", "[1000.0]"]),
    ("uncertainty-not-numbers", edit((("uncertainty",), {"current": ["slow", 0.0]})),
     "uncertainty.current[0]", ["must be a number", "'slow'"]),
]


@pytest.mark.parametrize(("text", "key", "fragments"),
                         [pytest.param(t, k, f, id=i) for i, t, k, f in CONFIG_CASES])
def test_bad_config_is_refused_naming_file_key_and_value(tmp_path, text, key, fragments):
    path = tmp_path / "ship.yaml"
    path.write_text(text, encoding="utf-8")
    where = [f"file {str(path)!r}"] + ([f"key {key!r}"] if key else [])
    with pytest.raises(ConfigError, match=all_of(*where, *fragments)) as info:
        fs.load_model(path)
    assert info.value.file == str(path)
    assert info.value.key == key
    assert isinstance(info.value, ValueError)


# BASE's numbers are easy to check, not a hull's: its drag at 10 m/s is its weight
@pytest.mark.filterwarnings("ignore::fuzzyship.errors.UnitsWarning")
def test_base_config_is_valid(tmp_path):
    """Every config case is BASE with one thing broken, so BASE itself must load."""
    path = tmp_path / "ship.yaml"
    path.write_text(dump({**BASE, "manoeuvres": [MANOEUVRE]}), encoding="utf-8")
    model = fs.load_model(path)
    assert model.total_mass == 1100.0 and model.propeller is not None


def test_missing_file_names_it(tmp_path):
    path = tmp_path / "nowhere.yaml"
    with pytest.raises(ConfigError, match=all_of(f"file {str(path)!r}", "file not found")):
        fs.load_model(path)


def test_case_count_is_at_least_thirty():
    # the issue asks for at least 30 distinct kinds of bad input
    assert len(API_CASES) + len(CONFIG_CASES) >= 30
    ids = [c[0] for c in API_CASES] + [f"config-{c[0]}" for c in CONFIG_CASES]
    assert len(set(ids)) == len(ids), "case ids must be distinct"


# -- no NaN leaks for valid edge inputs --------------------------------------------------


@cache
def fine() -> SurgeModel:
    """A very small tolerance: hundreds of rules."""
    return small(tolerance=1e-4)


@cache
def example(name: str) -> SurgeModel:
    return fs.load_model(CONFIGS / f"{name}.yaml")


MODELS = {
    "small": ship,
    "fine": fine,
    "container": container,
    "cybership2": lambda: example("cybership2"),
    "paper": lambda: example("paper_example"),
}


def _edge_values(model: SurgeModel):
    """Everything the model computes at the ends of its range and at rest."""
    lo, hi = model.speed_range
    ends = np.array([lo, hi])
    out = {
        "resistance": model.resistance(ends),
        "resistance_bounds": np.array(model.resistance_bounds(ends)),
        "rule_weights": model.rule_weights(ends),
        "regime_weights": model.regime_weights(ends),
        "thrust_for_speed": model.thrust_for_speed(ends),
    }
    for line in fs.model.LINES:
        out[f"derivative_{line}"] = model.resistance_derivative(ends, line=line)
        out[f"rhs_{line}"] = model.derivative(0.0, ends, 0.0, line=line)
        out[f"rhs_scalar_{line}"] = np.array([model.derivative(0.0, lo, 0.0, line=line),
                                              model.derivative(0.0, hi, 0.0, line=line)])
        # with no thrust a step from the low end may leave the range: held there
        out[f"step_{line}"] = model.step(ends, 0.0, 1.0, line=line, on_exit="clip")
        out[f"step_scalar_{line}"] = np.array([
            model.step(lo, 0.0, 1.0, line=line, on_exit="clip"),
            model.step(hi, 0.0, 1.0, line=line, on_exit="clip")])
        out[f"linearize_{line}"] = np.array(
            [[m.A[0, 0], m.B[0, 0], m.affine] for m in (model.jacobian(lo, line),
                                                         model.jacobian(hi, line))])
        # the thrust that holds each end is in range, and its steady speed is that end
        r_lo, r_hi = model.thrust_for_speed(ends, line=line)
        out[f"equilibrium_{line}"] = np.array([model.equilibrium_speed(r_lo, line),
                                               model.equilibrium_speed(r_hi, line)])
    out["band_at_t0"] = model.band([0.0])
    out["local_models"] = np.array([[m.A[0, 0], m.affine, m.affine_lower_speed,
                                     m.affine_upper_speed] for m in model.local_models()])
    return out


@pytest.mark.parametrize("name", MODELS)
def test_no_nan_at_the_range_ends(name):
    model = MODELS[name]()
    for what, value in _edge_values(model).items():
        assert np.all(np.isfinite(value)), f"{name}: {what} = {value!r}"


@pytest.mark.parametrize("name", MODELS)
def test_no_nan_in_simulations_from_the_boundary(name):
    model = MODELS[name]()
    lo, hi = model.speed_range
    m = model.total_mass
    tau = m / max(r.slope for r in model.rules)  # fastest time constant [s]
    t = np.linspace(0.0, 200.0 * tau, 101)
    runs = {
        "at rest, zero thrust": dict(thrust=0.0, u0=lo),
        "top speed, zero thrust": dict(thrust=0.0, u0=hi),
        "both ends at once": dict(thrust=np.zeros(2), u0=np.array([lo, hi])),
        "tiny thrust from rest": dict(thrust=1e-9, u0=lo),
        "hold the top speed": dict(thrust=float(model.thrust_for_speed(hi, "lower_bound")),
                                   u0=hi),
    }
    for what, kwargs in runs.items():
        with warnings.catch_warnings():
            # holding the top speed lets the upper bound leave the range: allowed here
            warnings.simplefilter("ignore", fs.DomainWarning)
            res = model.simulate(t=t, reference=True, **kwargs)
        for field in ("nominal", "lower", "upper", "band", "reference", "numerical_margin"):
            value = getattr(res, field)
            assert np.all(np.isfinite(value)), f"{name}, {what}: {field} has NaN or inf"


def test_rest_at_the_lower_end_is_no_domain_exit():
    # zero thrust at u0 = lo: the true speed and the lower bound stay at lo exactly; the
    # integration margin of the moving upper bound must not push the lower one out
    model = container()
    res = model.simulate(0.0, np.linspace(0.0, 1e5, 51), 0.0)
    assert res.exits == () and res.ok and bool(np.all(res.valid))
    assert np.all(res.lower == 0.0)


def test_no_nan_for_edge_curves_and_intervals():
    values = [
        linearize(CURVE, 0.0, 1e-6).speed_band,  # a tiny interval at rest
        linearize(CURVE, 9.999999, 10.0).speed_band,  # a tiny interval far out
        linearize(PowerLaw(1.0, 0.5), 0.0, 1.0).speed_band,  # infinite slope at 0
        linearize(PowerLaw(1.0, 1.0), 0.0, 1.0).speed_band,  # a straight line
        linearize(TabulatedResistance([0, 1, 2], [0, 1, 4]), 0.0, 2.0).speed_band,
        *fs.partition(CURVE, 0.0, 10.0, 1e-5),  # a very small tolerance
        *fs.rule_nodes(CURVE, 0.0, 10.0, 1e-5),
        *container().propeller.net_thrust(np.array([0.0, 0.0, 17.0]), np.array([0.0, 1.0, 0.0])),
        *Membership("trapmf", (0.0, 0.0, 4.0, 6.0))(np.array([0.0, 6.0, -INF, INF])),
        *Membership("gaussmf", (5.0, 1e-100))(np.array([5.0, 5.0 + 1e-90, INF])),
    ]
    assert np.all(np.isfinite(values)), values


# -- no assert in the package ------------------------------------------------------------


def test_source_never_uses_assert():
    # assert vanishes under python -O; the package must raise instead (style.md item 6)
    pattern = re.compile(r"^\s*assert ", re.MULTILINE)
    files = sorted(SRC.glob("*.py"))
    assert len(files) >= 10
    offenders = [
        f"{path.name}:{text.count(chr(10), 0, m.start()) + 1}"
        for path in files
        for text in [path.read_text(encoding="utf-8")]
        for m in pattern.finditer(text)
    ]
    assert offenders == [], f"assert statements in src: {offenders}"


def test_small_messages_a_new_user_met():
    # a new user's review, 2026-12-24: each message now says what to do
    import fuzzyship as fs
    from fuzzyship.errors import DomainError

    with pytest.raises(ParameterError, match=r"got 2.1 \(a number: write the string '2.1'\)"):
        fs.paper.table(2.1)
    with pytest.raises(ParameterError, match=r"PolynomialResistance, .* got \(0.7, 1.3\) "
                                             r"\(coefficients of a polynomial"):
        fs.curves.as_curve((0.7, 1.3))
    ship = fs.load_model(Path(__file__).parents[1] / "configs" / "container_ship.yaml")
    with pytest.raises(DomainError, match=r"u0 - current = -0.3 m/s is outside .*: the speed "
                                          r"through the water u - current is negative there"):
        ship.simulate(1e6, np.linspace(0.0, 10.0, 3), 0.0, current=0.3)
    with pytest.raises(DomainError) as above:  # beyond the top: no astern hint
        ship.simulate(1e6, np.linspace(0.0, 10.0, 3), 16.5, current=-1.0)
    assert "astern" not in str(above.value)
