"""Adapter to CasADi: the surge model as symbolic functions for MPC and optimisation.

CasADi is an optional dependency (``pip install "fuzzyship[mpc]"``, which also brings
do-mpc); it is imported only when a function here is called.

* :func:`to_casadi` gives ``casadi.Function`` ``f(u, thrust) -> du/dt`` [m/s^2] of one
  blended line, the right-hand side a do-mpc model, an acados OCP or a hand-written
  CasADi MPC needs (``notebooks/05_mpc.ipynb``).
* :func:`casadi_resistance` gives the blended resistance ``R_line(u)`` [N] alone.

``line="exact"`` gives the same for the hull curve itself, the non-linear ship the
bounds enclose, for a CasADi plant simulator.

Both are rebuilt from the model's :class:`~fuzzyship.blend.BlendTable`, the same
per-cell quadratics and memberships the engine evaluates, so they agree with
:meth:`SurgeModel.derivative <fuzzyship.model.SurgeModel.derivative>` to rounding
(``tests/test_mpc.py`` checks 1e-12 for every membership shape and curve kind). Cells
are selected with ``if_else`` (a piecewise polynomial in ``u``: ``casadi.interpolant``
has no SX form), so the expressions work in SX and MX graphs and CasADi's automatic
derivatives are the analytic ones away from rule nodes and membership corners.

Signal names
------------
===============  =================================================  =========
``u``            surge speed (state)                                [m/s]
``thrust``       net surge force on the hull (input)                [N]
``shaft_speed``  shaft speed (input, needs a propeller)             [rev/s]
``disturbance``  extra force on the hull (``disturbance=True``)     [N]
``current``      water speed along the ship (``disturbance=True``)  [m/s]
``dudt``         surge acceleration (output)                        [m/s^2]
``R``            blended resistance (output)                        [N]
===============  =================================================  =========

Line names are those of :meth:`SurgeModel.derivative`, by the speed bound each line
gives: ``'lower_bound'`` is the upper resistance line (the slow ship), ``'upper_bound'``
the lower one (the fast ship). The deprecated ``'upper'`` and ``'lower'`` name the
resistance lines (``'upper'`` gives the lower speed bound) and warn.
As in :mod:`fuzzyship.control`, nothing here checks the speed range: beyond it the
blend continues as a straight line (:mod:`fuzzyship.blend`) and is not a bound.
"""

from __future__ import annotations

from . import blend
from .curves import PolynomialResistance, PowerLaw, TabulatedResistance
from .errors import ParameterError, install_hint, join, warn_deprecated
from .propulsion import RPM_INPUT_DEPRECATED, require_plain_propeller, rev_per_s_to_rpm

__all__ = ["to_casadi", "casadi_resistance"]

_INPUTS = ("thrust", "shaft_speed")


def _import_casadi():
    try:
        import casadi
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            f"fuzzyship.mpc needs CasADi; install it with {install_hint('mpc')} "
            "(or pip install casadi)"
        ) from exc
    return casadi


def _check_line(line):
    """``(blend table index or None for 'exact', canonical name)`` of a line name."""
    if line == "exact":
        return None, "exact"
    index = blend.line_index(line, extra=("exact",))
    return index, blend.LINE_NAMES[index]


def _curve_expression(ca, curve, u):
    """The hull curve ``R(u)`` [N] itself, for the curve kinds that have a closed form."""
    if isinstance(curve, PowerLaw):
        return curve.coefficient * ca.sign(u) * ca.fabs(u) ** curve.exponent
    if isinstance(curve, PolynomialResistance):
        a = ca.fabs(u)
        total = 0.0
        for c in reversed(curve.coefficients):  # Horner in |u|, as the curve does
            total = (total + c) * a
        return ca.sign(u) * total
    if isinstance(curve, TabulatedResistance):
        x, c = curve.pieces
        value = None
        # beyond the table the end cubics continue: the curve itself refuses there
        for i in range(c.shape[1] - 1, -1, -1):
            z = u - float(x[i])
            q = float(c[3, i]) + z * (float(c[2, i]) + z * (float(c[1, i]) + z * float(c[0, i])))
            value = q if value is None else ca.if_else(u < float(x[i + 1]), q, value)
        return value
    raise ParameterError(
        f"line='exact' needs a resistance curve with a closed form (power law, polynomial "
        f"or table); the model's {type(curve).__name__} is a black box: sample it into a "
        "fuzzyship.TabulatedResistance"
    )


def _line_expression(ca, model, line_index, u):
    if line_index is None:
        return _curve_expression(ca, model.curve, u)
    return _resistance_expression(ca, model.table, line_index, u)


# -- memberships ----------------------------------------------------------------------
# Symbolic twins of fuzzyship.membership.membership_eval (the reference they are tested
# against), with the same parameter order. Conditions on the *parameters* are decided
# here in Python; conditions on u become if_else, whose untaken branch never leaks a
# NaN (SX if_else is a masked select).


def _ramp_up(ca, u, a, b):
    if a < b:
        return (ca.fmin(ca.fmax(u, a), b) - a) / (b - a)
    return ca.if_else(u >= a, 1.0, 0.0)  # a shoulder: a step


def _ramp_down(ca, u, c, d):
    if c < d:
        return (d - ca.fmin(ca.fmax(u, c), d)) / (d - c)
    return ca.if_else(u <= d, 1.0, 0.0)


def _sigmoid(ca, z):
    # 1/(1 + exp(-z)) from exp(-|z|): finite value and derivative for any z
    return ca.if_else(z >= 0, 1.0 / (1.0 + ca.exp(-z)), ca.exp(z) / (1.0 + ca.exp(z)))


def _s_spline(ca, u, a, b):
    """scikit-fuzzy's smf: 0 below a, 1 above b, quadratic halves meeting at 1/2."""
    w, m = b - a, 0.5 * (a + b)
    uc = ca.fmin(ca.fmax(u, a), b)
    return ca.if_else(uc < m, 2.0 * ((uc - a) / w) ** 2, 1.0 - 2.0 * ((uc - b) / w) ** 2)


def _membership(ca, membership, u):
    """The membership degree [-] of ``membership`` at the symbol ``u`` [m/s]."""
    p = [float(x) for x in membership.params]
    shape = membership.shape
    if shape == "trimf":
        return ca.fmin(_ramp_up(ca, u, p[0], p[1]), _ramp_down(ca, u, p[1], p[2]))
    if shape == "trapmf":
        return ca.fmin(_ramp_up(ca, u, p[0], p[1]), _ramp_down(ca, u, p[2], p[3]))
    if shape == "gaussmf":
        return ca.exp(-((u - p[0]) ** 2) / (2.0 * p[1] ** 2))
    if shape == "gauss2mf":
        left = ca.exp(-((u - p[0]) ** 2) / (2.0 * p[1] ** 2))
        right = ca.exp(-((u - p[2]) ** 2) / (2.0 * p[3] ** 2))
        return ca.if_else(u <= p[0], left, ca.if_else(u > p[2], right, 1.0))
    if shape == "gbellmf":
        a, b, c = p[0], p[1], p[2]
        # ((u - c)/a)^2 to the power b: smooth at the centre for b >= 1/2
        return 1.0 / (1.0 + (((u - c) / a) ** 2) ** b)
    if shape == "sigmf":
        return _sigmoid(ca, p[1] * (u - p[0]))
    if shape == "psigmf":
        return _sigmoid(ca, p[1] * (u - p[0])) * _sigmoid(ca, p[3] * (u - p[2]))
    if shape == "dsigmf":
        return ca.fmax(_sigmoid(ca, p[1] * (u - p[0])) - _sigmoid(ca, p[3] * (u - p[2])), 0.0)
    if shape == "smf":
        return _s_spline(ca, u, p[0], p[1])
    if shape == "zmf":
        return 1.0 - _s_spline(ca, u, p[0], p[1])
    if shape == "pimf":
        return ca.fmin(_s_spline(ca, u, p[0], p[1]), 1.0 - _s_spline(ca, u, p[2], p[3]))
    raise ParameterError(f"no CasADi form for membership shape {shape!r}")  # pragma: no cover


# -- the blend ------------------------------------------------------------------------


def _cell_value(ca, cells, line, u):
    """Regime line ``line`` on the cell that holds ``u``: ``c0 + x (c1 + x c2)``."""
    nodes = cells.nodes
    coef = cells.coefficients[line]
    value = None
    # from the right: cell j is taken while u < nodes[j + 1], the last one otherwise
    for j in range(coef.shape[0] - 1, -1, -1):
        c0, c1, c2 = (float(c) for c in coef[j])
        x = u - float(nodes[j])
        q = c0 + x * (c1 + x * c2)
        value = q if value is None else ca.if_else(u < float(nodes[j + 1]), q, value)
    return value


def _resistance_expression(ca, table, line, u):
    """``R_line(u)`` [N] of ``table`` as a CasADi expression of the symbol ``u``."""
    lo, hi = table.speed_range
    # not fmin(fmax(u, lo), hi): its derivative at a tie is 1/2, which halved the slope
    # at the range's ends, and it turned a NaN speed into lo; a comparison with NaN is
    # false, so this passes it on
    uc = ca.if_else(u < lo, lo, ca.if_else(u > hi, hi, u))
    num = 0.0
    den = 0.0
    for cells in table.cells:
        mu = _membership(ca, cells.membership, uc)
        num = num + mu * _cell_value(ca, cells, line, uc)
        den = den + mu
    s_lo, s_hi = table.edge_slopes
    # the straight continuation outside the range (see fuzzyship.blend)
    return (num / den + ca.if_else(u > hi, s_hi * (u - hi), 0.0)
            + ca.if_else(u < lo, s_lo * (u - lo), 0.0))


def _net_thrust_expression(ca, propeller, u, n):
    """Net propeller thrust [N] at speed ``u`` [m/s] and shaft speed ``n`` [rev/s]: the
    expanded form of :meth:`Propeller.net_thrust <fuzzyship.propulsion.Propeller>`."""
    d = propeller.diameter
    a = (1.0 - propeller.wake_fraction) * u / d  # [1/s], J = a / n
    m = ca.fabs(n)
    s = ca.sign(n)
    total = 0.0
    for j, k in enumerate(propeller.kt):
        if k == 0.0:
            continue
        if j == 0:
            total = total + k * n * m
        elif j == 1:
            total = total + k * a * m
        else:  # 0 at n = 0, like the numeric forms
            safe = ca.if_else(n != 0, m, 1.0)
            total = total + ca.if_else(n != 0, k * a**j * s ** (j - 1) * safe ** (2 - j), 0.0)
    return ((1.0 - propeller.thrust_deduction) * propeller.water_density * d**4) * total


def casadi_resistance(model, line: str = "nominal", *, symbol: str = "SX"):
    """The blended resistance ``R_line(u)`` [N] as a ``casadi.Function``.

    Parameters
    ----------
    model : SurgeModel or path
    line : {'nominal', 'lower_bound', 'upper_bound', 'exact'}
        Which blended line, by the speed bound it gives: 'lower_bound' is the upper
        resistance line (more resistance). 'exact' is the hull curve ``model.curve``
        itself (power laws, polynomials and tables). The deprecated 'upper'/'lower'
        name the resistance lines.
    symbol : {'SX', 'MX'}
        The CasADi symbol type the function is built from.

    Returns
    -------
    casadi.Function
        ``R(u) -> R`` with input ``u`` [m/s] and output ``R`` [N].
    """
    from .config import as_model

    model = as_model(model)
    ca = _import_casadi()
    li, line = _check_line(line)
    sym = _symbol(ca, symbol)
    u = sym.sym("u")
    return ca.Function(f"R_{line}", [u], [_line_expression(ca, model, li, u)], ["u"], ["R"])


def _symbol(ca, symbol):
    if symbol not in ("SX", "MX"):
        raise ParameterError(f"symbol must be 'SX' or 'MX', got {symbol!r}")
    return getattr(ca, symbol)


def to_casadi(model, line: str = "nominal", *, input: str = "thrust",
              disturbance: bool = False, symbol: str = "SX", name: str | None = None):
    """The surge dynamics ``du/dt = (F + d - R_line(u - u_c)) / m`` as a ``casadi.Function``.

    Parameters
    ----------
    model : SurgeModel or path
        The plant; ``m`` is its :attr:`~fuzzyship.model.SurgeModel.total_mass` [kg].
    line : {'nominal', 'lower_bound', 'upper_bound', 'exact'}
        Which blended line, as in :meth:`SurgeModel.derivative`, by the speed bound it
        gives: 'lower_bound' (the upper resistance line, the slow ship) and
        'upper_bound' (the fast ship). Two functions, one per bounding line, are the two
        scenarios of a robust multi-stage MPC. The deprecated 'upper'/'lower' name the
        resistance lines.
        'exact' is the non-linear ship ``m du/dt = F - R(u)`` with the hull curve
        itself (power laws, polynomials and tables; a black-box callable has no
        symbolic form), for a plant simulator.
    input : {'thrust', 'shaft_speed'}
        The control input ``F``: the net thrust ``thrust`` [N], or the shaft speed
        ``shaft_speed`` [rev/s], turned into net thrust by ``model.propeller`` at the
        speed through the water (as in :func:`fuzzyship.control.to_nlsys`). The
        deprecated ``'rpm'`` is a shaft speed in rev/min. A symbolic function cannot
        refuse a shaft speed beyond the propeller's ``max_shaft_speed``, as
        ``to_nlsys`` does: bound it in the optimiser.
    disturbance : bool
        Add two inputs: ``disturbance`` ``d`` [N], an extra force on the hull, and
        ``current`` ``u_c`` [m/s], the water's speed along the ship, on which R and the
        propeller act through ``u - u_c`` (the quantities :class:`~fuzzyship.Uncertainty`
        bounds). Without them ``d = u_c = 0``.
    symbol : {'SX', 'MX'}
        The CasADi symbol type the function is built from (SX is faster to evaluate and
        what do-mpc uses).
    name : str, optional
        The function's name; default ``"surge_<line>"``.

    Returns
    -------
    casadi.Function
        ``f(u, thrust) -> dudt`` (or ``f(u, shaft_speed, disturbance, current)``), with
        named
        inputs and output. Call it on numbers, or on symbols to embed it in a larger
        expression (``f(x, T)`` with SX ``x`` gives an SX expression).

    Raises
    ------
    ImportError
        If CasADi is missing (``pip install "fuzzyship[mpc]"``).
    ParameterError
        For an unknown ``line``, ``input`` or ``symbol``, ``input='shaft_speed'`` on a
        model without a propeller, or ``line='exact'`` with a black-box curve.

    Examples
    --------
    >>> import fuzzyship as fs                                 # doctest: +SKIP
    >>> f = fs.to_casadi(fs.load_model("configs/container_ship.yaml"))  # doctest: +SKIP
    >>> float(f(8.0, 5e5))  # du/dt [m/s^2] at 8 m/s under 500 kN   # doctest: +SKIP
    """
    from .config import as_model

    model = as_model(model)
    ca = _import_casadi()
    li, line = _check_line(line)
    if input == "rpm":
        warn_deprecated(RPM_INPUT_DEPRECATED)
    elif input not in _INPUTS:
        raise ParameterError(f"input must be one of {join(_INPUTS)}, got {input!r}")
    if input != "thrust" and model.propeller is None:
        raise ParameterError(
            f"model {model.name!r} has no propeller, so it cannot take input={input!r}; "
            "use input='thrust' or give the model a propeller"
        )
    if input != "thrust":
        require_plain_propeller(model.propeller, "the CasADi expression",
                                "Use input='thrust' with that thrust, or a plain Propeller")
    sym = _symbol(ca, symbol)
    u = sym.sym("u")
    command = sym.sym(input)
    inputs, names = [u, command], ["u", input]
    through_water = u
    extra = 0.0
    if disturbance:
        d, current = sym.sym("disturbance"), sym.sym("current")
        inputs += [d, current]
        names += ["disturbance", "current"]
        through_water = u - current
        extra = d
    if input == "rpm":  # rev/min -> rev/s, rounded as rpm_to_rev_per_s rounds
        force = _net_thrust_expression(ca, model.propeller, through_water,
                                       command / rev_per_s_to_rpm(1.0))
    elif input == "shaft_speed":
        force = _net_thrust_expression(ca, model.propeller, through_water, command)
    else:
        force = command
    rhs = (force + extra - _line_expression(ca, model, li, through_water)) / model.total_mass
    return ca.Function(name or f"surge_{line}", inputs, [rhs], names, ["dudt"])
