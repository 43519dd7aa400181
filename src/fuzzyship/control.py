"""Adapter to python-control: the surge model as an ``nlsys`` or ``ss`` plant.

python-control is an optional dependency (``pip install "fuzzyship[control]"``); it is
imported only when one of these functions is called, so the rest of fuzzyship works
without it.

* :func:`to_nlsys` wraps the model as a ``NonlinearIOSystem`` for simulation and
  interconnection: the nominal Takagi-Sugeno speed, the nominal speed with its two
  bounds, or the exact non-linear ship (``model.curve``).
* :func:`to_statesp` is the Jacobian linearization at a speed, with its operating point.
* :func:`local_statesp` gives the linear part of every rule's local model, for
  gain-scheduled and PDC designs.
* :func:`controller_nlsys` wraps a :class:`~fuzzyship.controllers.ScheduledPI` so it
  can be interconnected with the plant.

Signal names
------------
===============  =================================================  =========
``thrust``       net surge force on the hull (input)                [N]
``disturbance``  extra force on the hull (``disturbance=True``)     [N]
``current``      water speed along the ship (``disturbance=True``)  [m/s]
``shaft_speed``  shaft speed (input, needs ``model.propeller``)     [rev/s]
``u``            surge speed (state and output)                     [m/s]
``u_nominal``    nominal TS speed (``which="bounds"``)              [m/s]
``u_lower``      guaranteed lower speed bound (``which="bounds"``)  [m/s]
``u_upper``      guaranteed upper speed bound (``which="bounds"``)  [m/s]
``offset``       constant-1 input carrying a rule's affine term     [-]
``u_ref``        speed reference (controller input)                 [m/s]
``z``            integral of ``u_ref - u`` (controller state)       [m]
===============  =================================================  =========

The plant functions handed to python-control have no side effects: they evaluate the
model and return, so the same system can be simulated many times.

``input="rpm"`` (a shaft speed in rev/min) is a deprecated spelling of
``input="shaft_speed"`` (rev/s); it still works, with a
:class:`~fuzzyship.errors.DeprecatedSpellingWarning`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import blend
from .errors import (
    DomainError,
    DomainExit,
    ParameterError,
    check_finite,
    install_hint,
    join,
    warn_deprecated,
)
from .propulsion import (
    RPM_INPUT_DEPRECATED,
    engine_computes_its_thrust,
    require_plain_propeller,
    rev_per_s_to_rpm,
    rpm_to_rev_per_s,
)

__all__ = ["to_nlsys", "to_statesp", "local_statesp", "controller_nlsys", "OperatingPoint",
           "range_exits"]

_WHICH = ("nominal", "bounds", "exact")
_INPUTS = ("thrust", "shaft_speed")

# State order of which="bounds": state k follows the blend table's line k (nominal,
# lower bound, upper bound; fuzzyship.blend.LINE_NAMES), as in fuzzyship.simulate.
_BOUND_STATES = tuple(f"u_{name}" for name in blend.TRAJECTORIES)


class OperatingPoint(NamedTuple):
    """The equilibrium a linearization is taken about.

    Attributes
    ----------
    speed : float
        Surge speed ``u0`` [m/s].
    thrust : float
        Net thrust ``T0 = R_nom(u0)`` [N] that holds it.
    shaft_speed : float or None
        Shaft speed [rev/s] that gives ``T0`` at ``u0``; None without a propeller, or,
        for a thrust input, where that shaft speed is beyond the propeller's
        ``max_rpm`` or the propeller's thrust is its own (not a plain Propeller's).
    """

    speed: float
    thrust: float
    shaft_speed: float | None

    @property
    def rpm(self) -> float | None:
        """Deprecated: the shaft speed [rev/min]; read :attr:`shaft_speed` [rev/s]."""
        warn_deprecated("OperatingPoint.rpm [rev/min] is deprecated: read .shaft_speed "
                        "[rev/s] (times 60 for rpm, fuzzyship.propulsion.rev_per_s_to_rpm)")
        return None if self.shaft_speed is None else rev_per_s_to_rpm(self.shaft_speed)


def _import_control():
    """Import python-control, or say how to install it."""
    try:
        import control
    except ImportError as exc:
        raise ImportError(
            "fuzzyship.control needs python-control >= 0.10.1, which is not installed; "
            f"install it with: {install_hint('control')}"
        ) from exc
    if not hasattr(control, "nlsys"):
        raise ImportError(
            f"fuzzyship.control needs python-control >= 0.10.1 (for control.nlsys), found "
            f"{getattr(control, '__version__', 'unknown')}; upgrade with: "
            f"{install_hint('control', upgrade=True)}"
        )
    return control


def _check_choice(name, value, allowed):
    if value not in allowed:
        raise ParameterError(f"{name} must be {join(allowed)}, got {value!r}")
    return value


def _check_input(input):
    """``input`` checked; the deprecated ``'rpm'`` is kept, with a warning."""
    if input == "rpm":
        warn_deprecated(RPM_INPUT_DEPRECATED)
        return input
    return _check_choice("input", input, _INPUTS)


def _propeller(model, input):
    if model.propeller is None:
        raise ParameterError(
            f"model {model.name!r} has no propeller, so it cannot take input={input!r}; "
            "use input='thrust' or give the model a propeller"
        )
    return model.propeller


def to_nlsys(model, *, which: str = "nominal", input: str = "thrust",
             disturbance: bool = False, name: str | None = None):
    """The surge model as a python-control non-linear I/O system.

    Parameters
    ----------
    model : SurgeModel or path
        The plant.
    which : {'nominal', 'bounds', 'exact'}
        * ``'nominal'``: one state ``u``, ``m du/dt = T - R_nom(u)`` (the TS blend);
        * ``'bounds'``: states ``u_nominal``, ``u_lower``, ``u_upper`` driven by the
          lines ``'nominal'``, ``'lower_bound'`` and ``'upper_bound'`` (the nominal,
          upper and lower blended resistance), as in :func:`fuzzyship.simulate.simulate`;
        * ``'exact'``: one state ``u``, ``m du/dt = T - R(u)`` with the hull resistance
          ``model.curve`` itself (no approximation), for closed-loop checks.
    input : {'thrust', 'shaft_speed'}
        The control input: net thrust ``thrust`` [N], or shaft speed ``shaft_speed``
        [rev/s] turned into net thrust by ``model.propeller`` at each state's own speed.
        The deprecated ``'rpm'`` is a shaft speed in rev/min.
    disturbance : bool
        Add the inputs ``disturbance`` [N], an extra force on the hull, and ``current``
        [m/s], the water's speed along the ship: R and the propeller then act on the
        speed through the water ``u - current`` (the quantities
        :class:`~fuzzyship.uncertainty.Uncertainty` bounds). Off, both are zero.
    name : str, optional
        System name; python-control makes one up when it is None.

    Returns
    -------
    control.NonlinearIOSystem
        Continuous time; the outputs equal the states and carry the same names.

    Raises
    ------
    ImportError
        If python-control is missing (``pip install "fuzzyship[control]"``).
    ParameterError
        For an unknown ``which`` or ``input``, or ``input='shaft_speed'`` without a
        propeller.

    Notes
    -----
    The update function evaluates the blend past the range's ends too (trial stages of
    an adaptive solver may step just past an edge; the edge rules are then extrapolated,
    as in :mod:`fuzzyship.simulate`, and a stage of a loose solver can overshoot an
    edge by far more than rounding, so the plant itself cannot tell an exit from a
    trial). A speed outside ``model.speed_range`` is not bounded: check the response
    with :func:`range_exits` before trusting the bounds.

    The bounds' *exact* solutions enclose the true speed; a solver's error is not
    covered. python-control's ``input_output_response`` integrates with scipy's default
    ``rtol=1e-3``, and at that tolerance the true speed of the container ship from 2 m/s
    at 400 kN came 2.7e-4 m/s above ``u_upper`` (python-control 0.10.2). Give
    ``solve_ivp_kwargs=dict(rtol=1e-9, atol=1e-10)`` (no violation in the same run,
    ``tests/test_control.py``), or
    use :meth:`SurgeModel.simulate <fuzzyship.model.SurgeModel.simulate>`, whose bounds
    carry a margin for its own integration error (``result.numerical_margin``).

    The bounds enclose the true speed for an *exogenous* thrust input. With feedback,
    each bound must see the thrust evaluated at its own speed (comparison principle):
    ``input='shaft_speed'`` does this for the propeller, and
    :func:`fuzzyship.simulate.simulate` with a thrust callable ``f(t, u)`` does it for a
    static controller, whereas a controller wired to ``u_nominal`` alone feeds all three
    the same thrust and gives no guarantee.

    A shaft speed beyond the propeller's ``max_shaft_speed`` raises
    :class:`~fuzzyship.errors.DomainError` from inside the simulation, as in
    :func:`fuzzyship.simulate.simulate`; saturate the command first.
    """
    from .config import as_model

    model = as_model(model)
    _check_choice("which", which, _WHICH)
    _check_input(input)
    prop = _propeller(model, input) if input != "thrust" else None
    ct = _import_control()
    m = model.total_mass
    if input == "rpm":

        def force(x, inputs):  # net thrust at each state's own speed through the water [N]
            return prop.net_thrust(x, rpm_to_rev_per_s(inputs[0]))
    elif prop is not None:

        def force(x, inputs):  # net thrust at each state's own speed through the water [N]
            return prop.net_thrust(x, inputs[0])
    else:
        def force(x, inputs):
            return inputs[0]

    if which == "bounds":
        states = list(_BOUND_STATES)
        table_lines = np.arange(len(blend.LINE_NAMES))  # state k: line k

        def resistance(x):
            # one line family per state, in one vectorised call
            return blend.evaluate(model.table, x, table_lines)
    elif which == "nominal":
        states = ["u"]

        def resistance(x):
            return blend.evaluate(model.table, x, blend.NOMINAL)
    else:
        states = ["u"]
        curve = model.curve

        def resistance(x):
            return np.asarray(curve(x), dtype=float)

    names = [input, "disturbance", "current"] if disturbance else [input]

    def update(t, x, inputs, params):
        x = np.asarray(x, dtype=float)
        inputs = np.atleast_1d(inputs)
        if not np.all(np.isfinite(inputs)):
            # a NaN thrust gave NaN rates, on which python-control's solver hung
            bad = int(np.flatnonzero(~np.isfinite(inputs.astype(float)))[0])
            raise ParameterError(f"input {names[bad]!r} must be finite, got "
                                 f"{float(inputs[bad])!r} at t = {float(t)!r} s")
        if disturbance:
            water = x - inputs[2]  # the speed through the water [m/s]
            return (force(water, inputs) + inputs[1] - resistance(water)) / m
        return (force(x, inputs) - resistance(x)) / m

    def output(t, x, inputs, params):
        return np.asarray(x, dtype=float)

    return ct.nlsys(
        update, output, inputs=names, states=states, outputs=list(states), name=name
    )


#: The trajectory each state of :func:`to_nlsys` drives, as DomainExit names it.
_TRAJECTORY_OF_STATE = {"u": "nominal", "u_nominal": "nominal", "u_lower": "lower",
                        "u_upper": "upper"}


def range_exits(model, response, plant: str | None = None,
                current=None, *, which: str = "nominal") -> tuple[DomainExit, ...]:
    """Where a response of a :func:`to_nlsys` plant left ``model.speed_range``.

    The plant runs on past the range's ends along the blend's extension, where its
    lines no longer bound R, and cannot tell a trial stage from the solution, so this
    checks the solution: one :class:`~fuzzyship.errors.DomainExit` per state that left
    the range, at its first crossing (interpolated linearly between the outputs around
    it; the speed through the water ``u - current`` where the plant has a ``current``
    input).

    Parameters
    ----------
    model : SurgeModel
        The model the plant was made from.
    response : control.TimeResponseData
        From :func:`control.input_output_response` of that plant alone, or of an
        interconnection that holds it.
    plant : str, optional
        The plant's name in an interconnection, whose states python-control then
        labels ``plant_u`` or ``plant_u_nominal``; without it, the states labelled
        ``u``, ``u_nominal``, ``u_lower`` and ``u_upper``, or else those ending in
        ``_u_nominal``, ``_u_lower`` and ``_u_upper``.
    current : array_like, optional
        The plant's current input [m/s] at the response's times (or one number), for a
        plant made with ``disturbance=True``. By default the response's input labelled
        ``current`` (or ``<plant>_current``), else none: a current fed to the plant from
        inside an interconnection is not an input of the response, so give it here.
    which : {'nominal', 'bounds', 'exact'}
        The plant's ``which`` of :func:`to_nlsys`: it names the exit of a state ``u``,
        ``'nominal'`` or, for ``'exact'``, ``'exact'`` (the true ship, whose curve the
        model's lines no longer bound there). The states of ``'bounds'`` name themselves.

    Returns
    -------
    tuple of DomainExit
        Empty if every state stayed in the range (``scenario`` is 0).

    Raises
    ------
    ParameterError
        If the response holds no state of such a plant (naming its labels): an empty
        answer there would read as "stayed in the range".
    """
    _check_choice("which", which, _WHICH)
    speed_of_u = "exact" if which == "exact" else "nominal"
    lo, hi = model.speed_range
    t = np.asarray(response.time, dtype=float)
    states = np.atleast_2d(np.asarray(response.states, dtype=float))
    names = list(getattr(response, "state_labels", None) or ["u"] * states.shape[0])
    inputs = list(getattr(response, "input_labels", None) or [])
    plant_states = _plant_states(names, plant)
    if not plant_states and plant is not None:  # the plant alone, named all the same
        plant_states = _plant_states(names, None)
    if not plant_states:
        raise ParameterError(
            f"the response holds no state of a to_nlsys plant (its states are {names}); "
            "give plant= the plant's name in the interconnection")
    shift = 0.0
    if current is not None:
        shift = np.broadcast_to(check_finite("current", current), t.shape)
    else:
        rows = [k for k, label in enumerate(inputs)
                if label == "current" or (plant is not None and label == f"{plant}_current")]
        if rows:
            shift = np.atleast_2d(np.asarray(response.inputs, dtype=float))[rows[0]]
    exits = []
    for row, name in plant_states:
        water = states[row] - shift
        outside = np.flatnonzero((water < lo) | (water > hi))
        if not outside.size:
            continue
        k = int(outside[0])  # the first output outside
        edge = hi if water[k] > hi else lo
        when = float(t[k])
        if k > 0 and water[k] != water[k - 1]:
            when = float(t[k - 1] + (t[k] - t[k - 1]) * (edge - water[k - 1])
                         / (water[k] - water[k - 1]))
        trajectory = speed_of_u if name == "u" else _TRAJECTORY_OF_STATE[name]
        exits.append(DomainExit(0, trajectory, when, float(edge)))
    return tuple(exits)


def _plant_states(labels, plant) -> list[tuple[int, str]]:
    """``(row, to_nlsys state name)`` of a plant's states among a response's labels."""
    if plant is not None:
        prefix = f"{plant}_"
        return [(k, label[len(prefix):]) for k, label in enumerate(labels)
                if label.startswith(prefix) and label[len(prefix):] in _TRAJECTORY_OF_STATE]
    found = [(k, label) for k, label in enumerate(labels) if label in _TRAJECTORY_OF_STATE]
    if found:
        return found
    # an interconnection's prefixed bounds states are unambiguous; a bare "u" is not
    return [(k, name) for k, label in enumerate(labels) for name in _BOUND_STATES
            if label.endswith("_" + name)]


def to_statesp(model, u0: float, *, input: str = "thrust", name: str | None = None):
    """Jacobian linearization of the nominal TS model at speed ``u0``, as a ``control.ss``.

    Parameters
    ----------
    model : SurgeModel or path
        The plant.
    u0 : float
        Operating speed [m/s], inside ``model.speed_range``.
    input : {'thrust', 'shaft_speed'}
        Linearize in net thrust [N] or in shaft speed [rev/s] (needs a propeller). The
        deprecated ``'rpm'`` linearizes in rev/min.
    name : str, optional
        System name.

    Returns
    -------
    system : control.StateSpace
        ``d(du)/dt = A du + B dv``, ``dy = du`` in deviations ``du = u - u0`` and
        ``dv`` of the input from the operating point; state and output ``u``, input
        ``thrust`` or ``shaft_speed``.
    operating_point : OperatingPoint
        ``(speed, thrust, shaft_speed)`` about which the system holds.

    Notes
    -----
    With thrust input, ``A = -R_nom'(u0)/m`` and ``B = 1/m`` come from
    :meth:`SurgeModel.linearize`. With shaft speed ``n`` the net thrust ``T(u, n)`` adds
    its own speed dependence: ``A = (dT/du - R_nom'(u0))/m`` and ``B = (dT/dn)/m``
    per rev/s, at the ``n0`` with ``T(u0, n0) = R_nom(u0)``.
    """
    from .config import as_model

    model = as_model(model)
    _check_input(input)
    if input != "thrust":
        # its operating point and derivatives are the plain propeller's closed forms
        require_plain_propeller(_propeller(model, input), "the linearization",
                                "Linearize in thrust (input='thrust'), or use a plain "
                                "Propeller; to_nlsys runs its own net_thrust")
    u0 = float(check_finite("u0", u0))
    ct = _import_control()
    local = model.jacobian(u0)
    thrust0 = float(model.thrust_for_speed(u0))
    A = np.array(local.A, dtype=float)  # (1, 1) dynamics matrix [1/s]
    B = np.array(local.B, dtype=float)  # (1, 1) input matrix [1/kg]
    n0 = None
    if model.propeller is not None and engine_computes_its_thrust(model.propeller):
        try:
            n0 = float(model.propeller.shaft_speed_for(u0, thrust0))
        except DomainError:
            if input != "thrust":
                raise  # the linearization in shaft speed needs it
            # beyond max_rpm: a thrust input's linearization holds all the same
    if input != "thrust":
        prop = model.propeller
        A = A + float(prop.dthrust_du(u0, n0)) / model.total_mass
        dT_dn = float(prop.dthrust_dn(u0, n0))  # [N s]
        if input == "rpm":  # dT/d(rpm) = dT/dn * dn/d(rpm)
            dT_dn *= rpm_to_rev_per_s(1.0)
        B = np.array([[dT_dn / model.total_mass]])
    system = ct.ss(
        A, B, local.C, local.D, inputs=[input], states=["u"], outputs=["u"], name=name
    )
    return system, OperatingPoint(u0, thrust0, n0)


def local_statesp(model, *, affine: bool = False) -> tuple:
    """The local model of every rule as a ``control.ss``, in the order of ``model.rules``.

    Parameters
    ----------
    model : SurgeModel
        The plant.
    affine : bool
        If False (default), the linear part ``du/dt = A_i u + B_i T`` with input
        ``thrust``. If True, a second input ``offset`` with ``B = affine_i`` carries the
        rule's affine term: fed a constant 1, the system is the rule's nominal-line model
        ``m du/dt = T - (a_i u + c_i)`` exactly.

    Returns
    -------
    tuple of control.StateSpace
        Named ``'<regime>[<index>]'``; state and output ``u`` [m/s].

    Notes
    -----
    ``A_i = -a_i/m`` and ``B_i = 1/m`` (:meth:`SurgeModel.local_models`); the TS model is
    their blend with the normalised rule weights ``model.rule_weights(u)``.
    """
    ct = _import_control()
    systems = []
    for rule, local in zip(model.rules, model.local_models(), strict=True):
        B = np.array(local.B, dtype=float)  # (1, 1) thrust column
        D = np.array(local.D, dtype=float)
        inputs = ["thrust"]
        if affine:
            B = np.hstack([B, [[local.affine]]])  # (1, 2) thrust and offset
            D = np.hstack([D, [[0.0]]])
            inputs.append("offset")
        systems.append(
            ct.ss(
                local.A, B, local.C, D, inputs=inputs, states=["u"], outputs=["u"],
                name=f"{rule.regime}[{rule.index}]",
            )
        )
    return tuple(systems)


def controller_nlsys(controller, *, name: str | None = None):
    """A :class:`~fuzzyship.controllers.ScheduledPI` as a python-control I/O system.

    Parameters
    ----------
    controller : ScheduledPI
        The controller; its methods give the update and output functions.
    name : str, optional
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``u_ref`` and ``u`` [m/s], state ``z`` [m], output ``thrust`` [N]
        (with direct feedthrough of ``u``). ``control.interconnect`` joins it with
        :func:`to_nlsys` by these names.
    """
    for attr in ("thrust", "integrator_rate"):
        if not callable(getattr(controller, attr, None)):
            raise ParameterError(
                f"controller must be a fuzzyship.controllers.ScheduledPI, got {controller!r}"
            )
    ct = _import_control()

    def update(t, x, inputs, params):
        return np.atleast_1d(controller.integrator_rate(inputs[0], inputs[1], x[0]))

    def output(t, x, inputs, params):
        return np.atleast_1d(controller.thrust(inputs[0], inputs[1], x[0]))

    return ct.nlsys(
        update, output, inputs=["u_ref", "u"], states=["z"], outputs=["thrust"], name=name
    )
