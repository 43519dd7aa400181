"""The deprecated spellings of issue 12 still work, warn, and give the new spelling's result.

Part 1, shaft speed: the Python API is SI, so a shaft speed is ``shaft_speed=`` [rev/s]
(``input="shaft_speed"``, ``action="shaft_speed"``, ``kind="shaft_speed"``); the old
``rpm`` spellings [rev/min] keep working with a
:class:`~fuzzyship.errors.DeprecatedSpellingWarning` (a :class:`FutureWarning`) that
says what to write instead. Giving both spellings is a ParameterError.

Part 2, lines: a line is named by the speed bound it gives, ``'nominal'``,
``'lower_bound'`` and ``'upper_bound'`` (:data:`fuzzyship.blend.LINE_NAMES`). The old
``'upper'``/``'lower'`` named the resistance lines and keep that meaning (``'upper'``,
more resistance, is ``'lower_bound'``), with a warning.

Every test here asserts the warning, its message, that it points at the caller's line
(not inside fuzzyship), and that the result equals the new spelling's.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest

import fuzzyship as fs
from fuzzyship.errors import DeprecatedSpellingWarning, ParameterError
from fuzzyship.propulsion import rpm_to_rev_per_s
from fuzzyship.simulate import nominal_only, simulate

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
RPM_KEYWORD = (r"rpm= \[rev/min\] is deprecated: pass shaft_speed=rpm/60 \[rev/s\] "
               r"\(fuzzyship\.propulsion\.rpm_to_rev_per_s\)")
RPM_INPUT = r"input='rpm' \[rev/min\] is deprecated: pass input='shaft_speed'"
RPM_ACTION = r"action='rpm' \[rev/min\] is deprecated: pass action='shaft_speed'"


@pytest.fixture(scope="module")
def ship():
    return fs.load_model(CONFIGS / "container_ship.yaml")


def _one_warning(record, match):
    """The single deprecation warning of a call, pointing at this file."""
    ours = [w for w in record if issubclass(w.category, DeprecatedSpellingWarning)]
    assert len(ours) == 1, [str(w.message) for w in ours]
    assert issubclass(ours[0].category, FutureWarning)
    assert ours[0].filename == __file__, ours[0].filename  # the user's line, not ours
    assert re.search(match, str(ours[0].message)), str(ours[0].message)
    return ours[0]


def _same(a, b):
    for name in ("nominal", "lower", "upper", "numerical_margin"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


# -- rpm= ---------------------------------------------------------------------------------


@pytest.mark.parametrize("rpm, u0", [
    (120.0, 6.0),
    (np.array([70.0, 120.0, 150.0]), np.array([5.0, 6.0, 7.0])),
    (fs.Programme([0.0, 100.0, 100.0, 300.0], [80.0, 80.0, 120.0, 120.0]), 6.0),
], ids=["constant", "per-scenario", "programme"])
def test_simulate_rpm_warns_and_equals_shaft_speed(ship, rpm, u0):
    t = np.linspace(0.0, 300.0, 31)
    if isinstance(rpm, fs.Programme):
        shaft = fs.Programme(rpm.times, rpm_to_rev_per_s(rpm.values))
    else:
        shaft = rpm_to_rev_per_s(rpm)
    expected = ship.simulate(t=t, u0=u0, shaft_speed=shaft)
    with pytest.warns(FutureWarning) as record:
        old = ship.simulate(t=t, u0=u0, rpm=rpm)
    _one_warning(record, RPM_KEYWORD)
    _same(old, expected)


def test_simulate_rpm_callable(ship):
    t = np.linspace(0.0, 200.0, 21)

    def rpm(tt):
        return 90.0 + 0.1 * np.asarray(tt)

    expected = ship.simulate(t=t, u0=5.0, shaft_speed=lambda tt: rpm_to_rev_per_s(rpm(tt)))
    with pytest.warns(FutureWarning) as record:
        old = simulate(ship, t=t, u0=5.0, rpm=rpm)
    _one_warning(record, RPM_KEYWORD)
    _same(old, expected)


def test_nominal_only_rpm(ship):
    t = np.linspace(0.0, 300.0, 31)
    expected = nominal_only(ship, t=t, u0=6.0, shaft_speed=2.0)
    with pytest.warns(FutureWarning) as record:
        old = nominal_only(ship, t=t, u0=6.0, rpm=120.0)
    _one_warning(record, RPM_KEYWORD)
    np.testing.assert_array_equal(old, expected)


def test_monte_carlo_rpm(ship):
    rng = np.random.default_rng(4)
    rpm = rng.uniform(60.0, 150.0, 50)
    u0 = rng.uniform(0.0, 8.0, 50)
    expected = fs.monte_carlo(ship, [0.0, 600.0], u0=u0, shaft_speed=rpm_to_rev_per_s(rpm),
                              chunk_size=20)
    with pytest.warns(FutureWarning) as record:
        old = fs.monte_carlo(ship, [0.0, 600.0], u0=u0, rpm=rpm, chunk_size=20)
    _one_warning(record, RPM_KEYWORD)
    for a, b in zip(old.final, expected.final, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(old.inputs["shaft_speed"], rpm_to_rev_per_s(rpm))


def test_plot_inputs_rpm():
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure

    from fuzzyship import plot

    t = np.linspace(0.0, 10.0, 11)
    with pytest.warns(FutureWarning) as record:
        art = plot.plot_inputs(t, ax=Figure().add_subplot(), rpm=np.linspace(0.0, 120.0, 11))
    _one_warning(record, RPM_KEYWORD)
    new = plot.plot_inputs(t, ax=Figure().add_subplot(), shaft_speed=np.linspace(0.0, 2.0, 11))
    np.testing.assert_allclose(art["rpm"].get_ydata(), new["shaft_speed"].get_ydata(),
                               rtol=1e-15)


@pytest.mark.parametrize("call", [
    lambda s: s.simulate(t=[0.0, 10.0], u0=5.0, rpm=120.0, shaft_speed=2.0),
    lambda s: nominal_only(s, t=[0.0, 10.0], u0=5.0, rpm=120.0, shaft_speed=2.0),
    lambda s: fs.monte_carlo(s, [0.0, 10.0], u0=np.ones(3), rpm=120.0, shaft_speed=2.0),
    lambda s: fs.fit_trial(np.arange(5.0), np.ones(5), rpm=120.0, shaft_speed=2.0,
                           propeller=s.propeller),
], ids=["simulate", "nominal_only", "monte_carlo", "fit_trial"])
def test_both_spellings_are_refused(ship, call):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # refused before any warning
        with pytest.raises(ParameterError, match=r"shaft_speed \[rev/s\] or the deprecated "
                                                 r"rpm \[rev/min\], not both"):
            call(ship)


# -- input="rpm": python-control and CasADi ------------------------------------------------


def test_to_casadi_input_rpm(ship):
    pytest.importorskip("casadi")
    from fuzzyship.mpc import to_casadi

    u = np.linspace(0.5, 16.5, 40)
    rpm = np.linspace(-150.0, 150.0, 40)
    new = to_casadi(ship, "nominal", input="shaft_speed")
    with pytest.warns(FutureWarning) as record:
        old = to_casadi(ship, "nominal", input="rpm")
    _one_warning(record, RPM_INPUT)
    assert old.name_in() == ["u", "rpm"]
    np.testing.assert_array_equal(np.array(old(u, rpm)), np.array(new(u, rpm_to_rev_per_s(rpm))))


def test_to_nlsys_and_to_statesp_input_rpm(ship):
    ct = pytest.importorskip("control")
    from fuzzyship import control as fc

    t = np.linspace(0.0, 600.0, 61)
    rpm = np.interp(t, [0.0, 100.0, 600.0], [70.0, 70.0, 140.0])
    new = fc.to_nlsys(ship, which="bounds", input="shaft_speed")
    with pytest.warns(FutureWarning) as record:
        old = fc.to_nlsys(ship, which="bounds", input="rpm")
    _one_warning(record, RPM_INPUT)
    assert old.input_labels == ["rpm"]
    a = ct.input_output_response(old, t, rpm, initial_state=[7.0] * 3)
    b = ct.input_output_response(new, t, rpm_to_rev_per_s(rpm), initial_state=[7.0] * 3)
    np.testing.assert_allclose(a.outputs, b.outputs, rtol=1e-12, atol=1e-12)

    lin_n, op = fc.to_statesp(ship, 12.0, input="shaft_speed")
    with pytest.warns(FutureWarning) as record:
        lin_rpm, op_rpm = fc.to_statesp(ship, 12.0, input="rpm")
    _one_warning(record, RPM_INPUT)
    assert lin_rpm.input_labels == ["rpm"]
    np.testing.assert_array_equal(lin_rpm.A, lin_n.A)
    np.testing.assert_allclose(lin_rpm.B, lin_n.B * rpm_to_rev_per_s(1.0), rtol=1e-15)
    assert op_rpm == op
    with pytest.warns(FutureWarning, match=r"OperatingPoint\.rpm \[rev/min\] is deprecated: "
                                           r"read \.shaft_speed \[rev/s\]") as record:
        assert op.rpm == pytest.approx(60.0 * op.shaft_speed, rel=1e-15)
    _one_warning(record, "OperatingPoint.rpm")


# -- action="rpm": the gymnasium environments ------------------------------------------------


def test_env_action_rpm(ship):
    pytest.importorskip("gymnasium")
    from fuzzyship import envs

    with pytest.warns(FutureWarning) as record:
        old = envs.SurgeSpeedEnv(ship, action="rpm", dt=10.0, reference=9.0)
    _one_warning(record, RPM_ACTION)
    new = envs.SurgeSpeedEnv(ship, action="shaft_speed", dt=10.0, reference=9.0)
    np.testing.assert_allclose(old.action_space.high, 60.0 * new.action_space.high, rtol=1e-15)
    a, _ = old.reset(seed=1)
    b, _ = new.reset(seed=1)
    for rpm in (120.0, 90.0, 150.0, 0.0):
        a, ra, *_, ia = old.step([rpm])
        b, rb, *_, ib = new.step([rpm_to_rev_per_s(rpm)])
        np.testing.assert_array_equal(a, b)
        assert ra == rb
        assert (ia["speed_lower"], ia["speed_upper"]) == (ib["speed_lower"], ib["speed_upper"])

    with pytest.warns(FutureWarning) as record:
        vec = envs.SurgeSpeedVectorEnv(ship, 2, action="rpm", dt=10.0, reference=9.0)
    _one_warning(record, RPM_ACTION)
    vec.reset(seed=1)
    obs, *_ = vec.step(np.array([[120.0], [60.0]]))
    assert obs.shape == (2, 2)

    with pytest.warns(FutureWarning) as record:
        box = envs.default_action_bounds(ship, "rpm")
    _one_warning(record, RPM_ACTION)
    assert box == pytest.approx((0.0, 160.0), rel=1e-15)

    speeds = np.full((3, 2), 6.0)
    with pytest.warns(FutureWarning) as record:
        old_step = envs.step_speeds(ship, speeds, np.array([120.0, 60.0]), 10.0, "rpm")
    _one_warning(record, RPM_ACTION)
    new_step = envs.step_speeds(ship, speeds, np.array([2.0, 1.0]), 10.0, "shaft_speed")
    for x, y in zip(old_step, new_step, strict=True):
        np.testing.assert_array_equal(x, y)


# -- Manoeuvre(kind="rpm") ------------------------------------------------------------------------


def test_manoeuvre_kind_rpm(ship):
    with pytest.warns(FutureWarning) as record:
        old = fs.Manoeuvre("go", "rpm", (0.0, 100.0), (70.0, 120.0), 5.0, 300.0)
    _one_warning(record, r"Manoeuvre kind='rpm' \[rev/min\] is deprecated: pass "
                         r"kind='shaft_speed'")
    new = fs.Manoeuvre("go", "shaft_speed", (0.0, 100.0), rpm_to_rev_per_s([70.0, 120.0]), 5.0,
                       300.0)
    t_old, given_old = old.inputs(31)
    t_new, given_new = new.inputs(31)
    np.testing.assert_array_equal(t_old, t_new)
    assert list(given_old) == ["shaft_speed"]
    _same(ship.simulate(t=t_old, u0=old.u0, **given_old),
          ship.simulate(t=t_new, u0=new.u0, **given_new))


# -- part 2: lines named by the speed bound they give ------------------------------------------
#
# 'upper'/'lower' named the resistance lines: 'upper' (more resistance) gives the lower
# speed bound. They keep that meaning, with a warning naming the new spelling.

OLD_LINES = {"upper": "lower_bound", "lower": "upper_bound"}
LINE_MESSAGE = {
    "upper": r"line='upper' names the upper resistance line, which gives the lower speed "
             r"bound: write line='lower_bound'",
    "lower": r"line='lower' names the lower resistance line, which gives the upper speed "
             r"bound: write line='upper_bound'",
}


def test_line_names_have_one_home():
    from fuzzyship import blend, model

    assert blend.LINE_NAMES == ("nominal", "lower_bound", "upper_bound")
    assert model.LINES is blend.LINE_NAMES
    assert [blend.line_index(n) for n in blend.LINE_NAMES] == [blend.NOMINAL, blend.LOWER,
                                                              blend.UPPER]
    assert blend.TRAJECTORIES == ("nominal", "lower", "upper")


@pytest.mark.parametrize("old", sorted(OLD_LINES))
@pytest.mark.parametrize("method", ["derivative", "derivative_scalar", "step", "step_scalar",
                                    "jacobian", "thrust_for_speed", "equilibrium_speed",
                                    "resistance_derivative"])
def test_old_line_names_keep_their_meaning_and_warn(ship, old, method):
    u = np.array([3.0, 8.0, 12.5])
    calls = {
        "derivative": lambda line: ship.derivative(0.0, u, 9e5, line),
        "derivative_scalar": lambda line: ship.derivative(0.0, 8.0, 9e5, line),
        "step": lambda line: ship.step(u, 9e5, 30.0, line=line),
        "step_scalar": lambda line: ship.step(8.0, 9e5, 30.0, line=line),
        "jacobian": lambda line: ship.jacobian(8.0, line).A,
        "thrust_for_speed": lambda line: ship.thrust_for_speed(u, line),
        "equilibrium_speed": lambda line: ship.equilibrium_speed(9e5, line),
        "resistance_derivative": lambda line: ship.resistance_derivative(u, line),
    }
    new = calls[method](OLD_LINES[old])
    with pytest.warns(FutureWarning) as record:
        got = calls[method](old)
    _one_warning(record, LINE_MESSAGE[old])
    np.testing.assert_array_equal(got, new)


def test_old_line_names_in_an_array_warn_once_per_name(ship):
    u = np.full((3, 4), 8.0)
    new = ship.step(u, 9e5, 30.0, line=[["nominal"], ["lower_bound"], ["upper_bound"]])
    with pytest.warns(FutureWarning) as record:
        got = ship.step(u, 9e5, 30.0, line=[["nominal"], ["upper"], ["lower"]])
    ours = [w for w in record if issubclass(w.category, DeprecatedSpellingWarning)]
    assert sorted(str(w.message)[:12] for w in ours) == ["line='lower'", "line='upper'"]
    assert all(w.filename == __file__ for w in ours)
    np.testing.assert_array_equal(got, new)
    # the meaning did not flip: the upper resistance line gives the lower speed
    assert np.all(got[1] < got[0]) and np.all(got[0] < got[2])


@pytest.mark.parametrize("old", sorted(OLD_LINES))
def test_old_line_names_in_casadi(ship, old):
    pytest.importorskip("casadi")
    from fuzzyship.mpc import casadi_resistance, to_casadi

    u = np.linspace(0.5, 16.5, 30)
    new_f, new_r = to_casadi(ship, OLD_LINES[old]), casadi_resistance(ship, OLD_LINES[old])
    with pytest.warns(FutureWarning) as record:
        old_f = to_casadi(ship, old)
    _one_warning(record, LINE_MESSAGE[old])
    with pytest.warns(FutureWarning) as record:
        old_r = casadi_resistance(ship, old)
    _one_warning(record, LINE_MESSAGE[old])
    assert old_f.name() == new_f.name() == f"surge_{OLD_LINES[old]}"
    np.testing.assert_array_equal(np.array(old_f(u, 9e5)), np.array(new_f(u, 9e5)))
    np.testing.assert_array_equal(np.array(old_r(u)), np.array(new_r(u)))


@pytest.mark.parametrize("call", [
    lambda s: s.derivative(0.0, 8.0, 9e5, "middle"),
    lambda s: s.derivative(0.0, np.array([8.0]), 9e5, "middle"),
    lambda s: s.step(8.0, 9e5, 1.0, line="middle"),
    lambda s: s.jacobian(8.0, "middle"),
    lambda s: s.thrust_for_speed(8.0, "middle"),
    lambda s: s.equilibrium_speed(9e5, "middle"),
    lambda s: s.resistance_derivative(8.0, "middle"),
], ids=["derivative", "derivative_array", "step", "jacobian", "thrust_for_speed",
        "equilibrium_speed", "resistance_derivative"])
def test_unknown_line_lists_the_allowed_names(ship, call):
    with pytest.raises(ParameterError, match=r"line must be one of 'nominal', 'lower_bound' "
                                             r"or 'upper_bound', got 'middle'"):
        call(ship)


def test_unknown_line_in_an_array_and_in_casadi(ship):
    with pytest.raises(ParameterError, match=r"line must be one of 'nominal', 'lower_bound' "
                                             r"or 'upper_bound' or an array of them, got "
                                             r"'secant'"):
        ship.step(np.ones((2, 2)), 9e5, 1.0, line=[["nominal"], ["secant"]])
    pytest.importorskip("casadi")
    from fuzzyship.mpc import to_casadi

    with pytest.raises(ParameterError, match=r"line must be one of 'nominal', 'lower_bound', "
                                             r"'upper_bound' or 'exact', got 'middle'"):
        to_casadi(ship, "middle")
