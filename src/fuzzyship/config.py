"""YAML configs: read, validate and write :class:`~fuzzyship.model.SurgeModel` files.

This is the only module that sees a file or a dict from one (the pattern of pvlib's
``iotools``): it maps file keys to API names and reports every problem as a
:class:`~fuzzyship.errors.ConfigError` naming the file, the key path (such as
``regimes[1].membership.params``), the value and what is allowed. Unknown keys are
refused with a did-you-mean hint, since an unknown key is usually a typo, and so are
duplicate keys. Files are YAML 1.2 (ruamel.yaml), so ``1.5e5`` is a number, and
rewritten files (:func:`write_tuned`, :func:`write_fitted`) keep the user's comments.

Schema (units in brackets are the defaults; see ``units`` to change them)::

    name: Container ship (Son & Nomoto)   # optional label
    source: Fossen MSS container.m        # optional citation
    units:                                # optional; SI if absent
      speed: m/s                          # or knots (kn, knot, kt, kts), km/h, mph
      mass: kg                            # or tonnes (tonne, t)
      force: N                            # or kN, MN
    mass: 21753716.0                      # [kg] rigid-body mass, > 0 (1.5e5 is a number)
    added_mass: 653697.0                  # [kg] surge added mass, >= 0 (default 0), or
                                          # 'estimate' with law: holtrop (Soding 1982)
    resistance:
      law: power                          # R = coefficient*|u|**(exponent-1)*u
      coefficient: 6632.8                 # [force / speed**exponent], > 0
      exponent: 2.0                       # > 0
      # or: law: table, speed: [...], force: [...]   (>= 3 points, both increasing)
      # or: law: polynomial, coefficients: [c1, c2, ...]  R = sum c_k |u|**(k-1) u
      # or: law: holtrop, length: 205.0, beam: 32.0, ...  hull particulars, always SI,
      #     named as fuzzyship.hull.HoltropMennen's arguments; mass defaults to rho V
      # or: law: ittc57, length: ..., wetted_surface: ..., form_factor: ...
    speed_range: [0.0, 17.0]              # [speed] low < high
    tolerance: 0.05                       # [speed] largest speed band of a rule, > 0
    regimes:
      - name: manoeuvring
        membership: {shape: trapmf, params: [0.0, 0.0, 5.0, 8.0]}
        nodes: [...]                      # optional rule nodes [speed]
        tune: {free: [2, 3], bounds: [[4, 6], [7, 9]]}   # optional, for fuzzyship tune
      - name: sea
        membership: {shape: trapmf, params: [5.0, 8.0, 17.0, 17.0]}
    propeller:                            # optional; always SI
      diameter: 6.533                     # [m]
      kt: [0.527, -0.455]                 # K_T(J) coefficients, increasing powers
      wake_fraction: 0.184                # [-] in [0, 1)
      thrust_deduction: 0.175             # [-] in [0, 1)
      water_density: 1025.0               # [kg/m^3]
      max_rpm: 160.0                      # [rev/min]
    uncertainty:                          # optional interval parameters, each [low, high]
      resistance_factor: [0.85, 1.15]     # [-] > 0: the true resistance is k R(u - u_c)
      mass: [2.13e+7, 2.35e+7]            # [mass] > 0: total mass, added mass included
      disturbance_force: [-5.0e+4, 5.0e+4]  # [force] any time-varying extra force
      current: [-0.5, 0.0]                # [speed] water speed along the ship
      wake_fraction: [0.15, 0.22]         # [-] in [0, 1); needs a propeller
      thrust_deduction: [0.15, 0.20]      # [-] in [0, 1); needs a propeller
    manoeuvres:                           # optional, for fuzzyship simulate and tune
      - {name: accelerate, rpm: [120.0], times: [0.0], u0: 0.0, duration: 1500.0}
      - {name: push, thrust: [1.0e5, 2.0e5], times: [0.0, 60.0], u0: 2.0, duration: 600.0}

Times are in seconds and shaft speeds in rev/min whatever ``units`` says; the loaded
:class:`~fuzzyship.manoeuvres.Manoeuvre` of an ``rpm:`` manoeuvre is SI, of kind
``'shaft_speed'`` in rev/s, as the rest of the Python API.

Unit conversions (``s``, ``f`` the speed and force factors to SI): speeds, speed
ranges, tolerances, nodes, ``u0`` and the speed-like membership parameters are
multiplied by ``s``; the sigmoid slopes ``c`` [1/speed] are divided by ``s``; table
forces and manoeuvre thrusts are multiplied by ``f``; a power-law coefficient becomes
``coefficient * f / s**exponent`` and a polynomial's ``c_k * f / s**k``. In
``uncertainty``, ``current`` is a speed, ``disturbance_force`` a force and ``mass`` a
mass; the other three intervals have no unit.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import math
import os
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from ruamel.yaml import YAML
from ruamel.yaml.constructor import DuplicateKeyError
from ruamel.yaml.error import YAMLError
from ruamel.yaml.nodes import MappingNode, ScalarNode, SequenceNode

from .curves import PolynomialResistance, PowerLaw, TabulatedResistance
from .errors import (
    ConfigError,
    FuzzyshipError,
    ParameterError,
    UnitsWarning,
    did_you_mean,
    join,
    warn_at_caller,
)
from .hull import GRAVITY, PARTICULAR_UNITS, HoltropMennen, Ittc57, surge_added_mass
from .manoeuvres import Manoeuvre
from .membership import PARAM_ROLES, SHAPES, Membership
from .model import Regime, SurgeModel, check_coverage
from .propulsion import rev_per_s_to_rpm, rpm_to_rev_per_s
from .uncertainty import KEYS as UNCERTAINTY_KEYS
from .uncertainty import QUANTITIES as UNCERTAINTY_QUANTITIES
from .uncertainty import Uncertainty

__all__ = [
    "load",
    "load_model",
    "as_model",
    "save_model",
    "load_config",
    "model_from_dict",
    "model_to_dict",
    "unit_questions",
    "shown_in",
    "COASTING_LENGTH_SPAN",
    "VESSEL_MASS",
    "VESSEL_COASTING_LENGTH",
    "DRAG_TO_WEIGHT",
    "HULL_MASS",
    "DISPLACEMENT_MASS_SPAN",
    "write_tuned",
    "write_fitted",
    "LoadedConfig",
    "Manoeuvre",
    "TuneSpec",
    "KNOT",
    "UNITS",
    "PARAM_KIND",
]

#: One international knot [m/s].
KNOT = 1852.0 / 3600.0

#: Accepted units and their factor to SI, by quantity (the first is the default).
UNITS = {
    "speed": {"m/s": 1.0, "knots": KNOT, "kn": KNOT, "knot": KNOT, "kt": KNOT, "kts": KNOT,
              "km/h": 1.0 / 3.6, "mph": 0.44704},
    "mass": {"kg": 1.0, "tonnes": 1000.0, "tonne": 1000.0, "t": 1000.0},
    "force": {"N": 1.0, "kN": 1000.0, "MN": 1.0e6},
}

#: What each membership parameter measures, so that units convert correctly:
#: ``speed`` [speed], ``inverse`` [1/speed] (sigmoid slopes) or ``none`` [-]; derived
#: from each shape's :attr:`~fuzzyship.membership.ShapeSpec.param_roles`.
PARAM_KIND = {name: tuple(PARAM_ROLES[role] for role in spec.param_roles)
              for name, spec in SHAPES.items()}

_TOP_KEYS = (
    "name", "source", "units", "mass", "added_mass", "resistance", "speed_range",
    "tolerance", "regimes", "propeller", "uncertainty", "manoeuvres",
)
_REQUIRED = ("resistance", "speed_range", "tolerance", "regimes")  # and mass, see _masses
# hull-particular laws: their keys are the classes' own argument names, always SI
_HOLTROP_TEXT = ("revision", "correlation_surface")
_HOLTROP_KEYS = tuple(f.name for f in dataclasses.fields(HoltropMennen) if f.init)
_ITTC57_KEYS = tuple(f.name for f in dataclasses.fields(Ittc57) if f.init)
_LAWS = {
    "power": (("law", "coefficient", "exponent"), ("coefficient", "exponent")),
    "table": (("law", "speed", "force"), ("speed", "force")),
    "polynomial": (("law", "coefficients"), ("coefficients",)),
    "holtrop": (("law", *_HOLTROP_KEYS), ()),
    "ittc57": (("law", *_ITTC57_KEYS), ()),
}
_REGIME_KEYS = ("name", "membership", "nodes", "tune")
_PROPELLER_KEYS = (
    "diameter", "kt", "wake_fraction", "thrust_deduction", "water_density", "max_rpm",
)
_MANOEUVRE_KEYS = ("name", "thrust", "rpm", "times", "u0", "duration")


@dataclass(frozen=True)
class TuneSpec:
    """Which membership parameters of a regime the tuner may move, and their bounds.

    ``free`` are indices into the regime's ``params``; ``bounds`` (one ``(low, high)``
    per free index, SI units like the parameters) or None for the tuner's defaults.
    :func:`fuzzyship.tune.tune` accepts these as its ``free`` argument.
    """

    regime: str
    free: tuple[int, ...]
    bounds: tuple[tuple[float, float], ...] | None = None


@dataclass(frozen=True)
class LoadedConfig:
    """Everything a config file holds, in SI units.

    Attributes
    ----------
    model : SurgeModel
    tune : tuple of TuneSpec
        From the regimes' ``tune:`` keys (empty if none).
    manoeuvres : tuple of Manoeuvre
        From ``manoeuvres:`` (empty if absent); an ``rpm:`` one has kind
        ``'shaft_speed'``, its values in rev/s.
    source : str or None
        The ``source:`` citation.
    units : dict
        The unit names the file declared, e.g. ``{'speed': 'knots', ...}``.
    file : str or None
    unit_questions : tuple of str
        What :func:`unit_questions` asks about the file's numbers (empty if nothing looks
        like a unit slip); each was also a :class:`~fuzzyship.errors.UnitsWarning`.
    """

    model: SurgeModel
    tune: tuple[TuneSpec, ...] = ()
    manoeuvres: tuple[Manoeuvre, ...] = ()
    source: str | None = None
    units: dict = field(default_factory=lambda: {q: next(iter(t)) for q, t in UNITS.items()})
    file: str | None = None
    unit_questions: tuple[str, ...] = ()


class _Context:
    """The file name and units, so that every error can name them."""

    def __init__(self, file):
        self.file = None if file is None else str(file)
        self.units = {q: next(iter(t)) for q, t in UNITS.items()}
        self.factor = {q: 1.0 for q in UNITS}
        self.problems: list[ConfigError] = []

    @contextlib.contextmanager
    def section(self):
        """Record a section's error and go on, so that a file's problems are all
        reported at once (:meth:`raise_problems`)."""
        try:
            yield
        except ConfigError as exc:
            self.problems.extend(exc.problems)

    def raise_problems(self):
        if self.problems:
            raise ConfigError.several(self.problems)

    def error(self, key, message) -> ConfigError:
        return ConfigError(message, file=self.file, key=key or None)

    def speed(self, value_si: float) -> str:
        """A speed [m/s] as the file writes it, with its unit."""
        return f"{value_si / self.factor['speed']:.10g} {self.units['speed']}"

    @property
    def si_note(self) -> str:
        """What a model's (SI) message means in a file of other units."""
        si = {"speed": "m/s", "mass": "kg", "force": "N"}
        other = [q for q in si if self.factor.get(q, 1.0) != 1.0]
        if not other:
            return ""
        names = {"speed": "speeds", "mass": "masses", "force": "forces"}
        return (f" ({join([names[q] for q in other], 'and', quote=False)} in this message are "
                f"in {join([si[q] for q in other], 'and', quote=False)}; the file uses "
                f"{join([self.units[q] for q in other], 'and', quote=False)})")

    @contextlib.contextmanager
    def at(self, key):
        """Re-raise an error of a deeper layer as a ConfigError at ``key``."""
        try:
            yield
        except ConfigError:
            raise
        except FuzzyshipError as exc:
            raise self.error(key, str(exc)) from None


# -- YAML 1.2 (ruamel.yaml), duplicate keys refused ----------------------------------


def _safe_yaml() -> YAML:
    """A YAML 1.2 reader of plain Python objects: ``1.5e5`` is a number (YAML 1.1
    read it as text), and a duplicate key is an error, not a silent overwrite."""
    return YAML(typ="safe", pure=True)


def _parse(text: str, ctx: _Context):
    try:
        return _safe_yaml().load(text)
    except DuplicateKeyError as exc:
        line = exc.problem_mark.line + 1
        found = re.search(r'duplicate key "(.*?)"', str(exc.problem))
        name = found.group(1) if found else None
        path, first = _duplicate_place(text, exc.context_mark, name)
        where = f"at line {first} and again at line {line}" if first else f"again at line {line}"
        raise ctx.error(path, f"is given twice, {where}; each key may appear once per "
                              "mapping") from None
    except YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        if "'\\t'" in problem:
            problem += " (YAML indents with spaces, never tabs: replace the tab by spaces)"
        elif "expected <block end>" in problem:
            problem += (" (check this line's indentation against the lines above it: the "
                        "keys of one mapping, and the items of one list, start in the same "
                        "column)")
        elif "mapping values are not allowed" in problem:
            problem += (" (a line indented more than the key above it continues that key's "
                        "value; or a value holds ': ', which needs quotes)")
        raise ctx.error(None, f"is not valid YAML{where}: {problem}") from None


def _duplicate_place(text, mapping_mark, key):
    """``(path, line)`` of ``key``'s first occurrence in the mapping that starts at
    ``mapping_mark``, the path as the errors write it (``resistance.coefficient``,
    ``regimes[1].name``); ``(key, None)`` where it is not found (the composer does not
    refuse duplicates; construction does)."""
    if mapping_mark is None or key is None:
        return key, None
    stack = [(_compose(text), "")]
    while stack:
        node, path = stack.pop()
        if isinstance(node, MappingNode):
            if (node.start_mark.line, node.start_mark.column) == (mapping_mark.line,
                                                                  mapping_mark.column):
                for k, _ in node.value:
                    if isinstance(k, ScalarNode) and k.value == key:
                        return (f"{path}.{key}" if path else key), k.start_mark.line + 1
            stack.extend((v, f"{path}.{k.value}" if path else str(k.value))
                         for k, v in node.value if isinstance(k, ScalarNode))
        elif isinstance(node, SequenceNode):
            stack.extend((v, f"{path}[{i}]") for i, v in enumerate(node.value))
    return key, None


def _read_text(path, ctx: _Context) -> str:
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ctx.error(None, "file not found") from None
    except IsADirectoryError:
        raise ctx.error(None, "is a directory, not a YAML file") from None
    except UnicodeDecodeError as exc:
        raise ctx.error(None, f"is not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except OSError as exc:
        raise ctx.error(None, f"cannot be read: {exc.strerror}") from None


def load_config(path) -> dict:
    """Read a YAML file into a plain mapping (no validation), with clear parse errors.

    Raises
    ------
    ConfigError
        File missing or unreadable, invalid YAML (with line and column), a duplicate
        key, or a file that does not hold a mapping.
    ParameterError
        ``path`` is not a str or path-like (a mapping: use :func:`model_from_dict`).
    """
    if isinstance(path, dict):
        raise ParameterError(
            "a config is read from a YAML file: pass its path; build one from a mapping "
            "with fuzzyship.config.model_from_dict(data).model"
        )
    if not isinstance(path, (str, os.PathLike)):
        raise ParameterError(
            f"a config path must be a str or path-like, got {path!r} of type "
            f"{type(path).__name__}"
        )
    ctx = _Context(path)
    data = _parse(_read_text(path, ctx), ctx)
    if data is None:
        raise ctx.error(None, "is empty; a config needs at least the keys mass, "
                              f"{', '.join(_REQUIRED)}")
    if not isinstance(data, dict):
        raise ctx.error(None, f"must hold a mapping of keys at the top, got a "
                              f"{type(data).__name__}: {data!r}")
    return data


# -- small validators -------------------------------------------------------------


def _join(key, sub) -> str:
    return f"{key}.{sub}" if key else str(sub)


def _check_keys(ctx, key, mapping, allowed, required=(), *, collect=False):
    """Refuse a non-mapping, unknown keys and missing required ones; with ``collect``
    every unknown or missing key is recorded in ``ctx.problems`` instead of raising the
    first (the caller then checks only the keys that are there)."""
    if not isinstance(mapping, dict):
        raise ctx.error(key, f"must be a mapping of keys {list(allowed)}, got "
                             f"{type(mapping).__name__} {mapping!r}")
    for k in mapping:
        if k not in allowed:
            hint = did_you_mean(k, allowed, cutoff=0.6, style="; did you mean {!r}?") or "."
            error = ctx.error(_join(key, k), f"unknown key {k!r}{hint} Allowed keys: "
                                             f"{', '.join(allowed)}")
            if not collect:
                raise error
            ctx.problems.append(error)
    for k in required:
        if k not in mapping:
            error = ctx.error(_join(key, k), "is required but missing")
            if not collect:
                raise error
            ctx.problems.append(error)


_NUMBER_LIKE = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")
# "150 tonnes", "12 kn": a number with a unit written after it
_WITH_UNIT = re.compile(r"^([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-z/][\w/^]*)$")


def _number(ctx, key, value, *, positive=False, nonneg=False, fixed_unit=None) -> float:
    """A finite float from YAML; ``positive`` (> 0) or ``nonneg`` (>= 0) if asked.
    ``fixed_unit``: the key's unit whatever ``units:`` says (a hull particular's), for
    the hint to a number written with a unit."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        hint = ""
        if isinstance(value, str) and _NUMBER_LIKE.match(value.strip()):
            # quoted, or a form YAML 1.2 does not read as a number (.15e6)
            text = value.strip()
            if isinstance(_safe_yaml().load(text), (int, float)):
                hint = f"; it is quoted, so YAML reads it as text: write {text} without quotes"
            else:
                hint = (f"; YAML 1.2 does not read {text} as a number: write "
                        f"{float(text)!r}")
        elif isinstance(value, str) and value.strip()[-1:] in "eE" and _NUMBER_LIKE.match(
                value.strip()[:-1]):
            number = value.strip()[:-1]
            hint = (f"; it ends in an exponent without digits: write {number}, or for "
                    f"example {number}e3 for {float(number) * 1e3:g}")
        elif isinstance(value, str) and _WITH_UNIT.match(value.strip()) and fixed_unit:
            number, unit = _WITH_UNIT.match(value.strip()).groups()
            hint = (f"; numbers carry no unit in the file, and this hull particular is in "
                    f"{fixed_unit} whatever 'units:' says: "
                    + (f"write {number}" if unit == fixed_unit else
                       f"write its value in {fixed_unit}"))
        elif isinstance(value, str) and _WITH_UNIT.match(value.strip()):
            number, unit = _WITH_UNIT.match(value.strip()).groups()
            quantity = next((q for q, table in UNITS.items() if unit in table), None)
            example = (f"units: {{{quantity}: {unit}}}" if quantity else
                       "units: {mass: tonnes}; the units known are "
                       + "; ".join(f"{q}: {', '.join(t)}" for q, t in UNITS.items()))
            hint = (f"; numbers carry no unit in the file: write {number} and declare the "
                    f"unit once under 'units:' ({example})")
        raise ctx.error(key, f"must be a number, got {value!r} "
                             f"({type(value).__name__}){hint}")
    try:
        v = float(value)
    except OverflowError:
        v = math.inf
    if not math.isfinite(v):
        beyond = (" (YAML's .inf, or a number beyond the largest float, about 1.8e308)"
                  if v in (math.inf, -math.inf) else "")
        raise ctx.error(key, f"must be a finite number, got {value!r}{beyond}")
    if positive and not v > 0:
        raise ctx.error(key, f"must be > 0, got {value!r}")
    if nonneg and not v >= 0:
        raise ctx.error(key, f"must be >= 0, got {value!r}")
    return v


def _count(n: int) -> str:
    return f"{n} number" if n == 1 else f"{n} numbers"


def _numbers(ctx, key, value, *, length=None, min_length=None) -> list[float]:
    if not isinstance(value, list):
        what = (f"exactly {_count(length)}" if length is not None
                else f"at least {_count(min_length)}" if min_length else "numbers")
        raise ctx.error(key, f"must be a list of {what} such as [1.0, 2.0], got "
                             f"{type(value).__name__} {value!r}")
    if length is not None and len(value) != length:
        raise ctx.error(key, f"must hold exactly {_count(length)}, got {len(value)}: {value!r}")
    if min_length is not None and len(value) < min_length:
        raise ctx.error(key, f"must hold at least {_count(min_length)}, got {len(value)}: "
                             f"{value!r}")
    return [_number(ctx, f"{key}[{i}]", v) for i, v in enumerate(value)]


def _increasing(ctx, key, values, raw, what="increase strictly", *, strict=True):
    for i in range(1, len(values)):
        if not (values[i] > values[i - 1] if strict else values[i] >= values[i - 1]):
            raise ctx.error(f"{key}[{i}]", f"must {what}, but {key}[{i}] = {raw[i]!r} "
                                           f"follows {key}[{i - 1}] = {raw[i - 1]!r}")


def _string(ctx, key, value) -> str:
    if not isinstance(value, str) or not value.strip():
        hint = (f"; YAML reads {value!r} as a {type(value).__name__}: quote it, "
                f"'{value}'" if isinstance(value, (int, float, bool)) else "")
        raise ctx.error(key, f"must be a non-empty string, got {value!r}{hint}")
    return value


# -- sections ----------------------------------------------------------------------


def _units(ctx, data):
    raw = data.get("units")
    if raw is None:
        return
    _check_keys(ctx, "units", raw, tuple(UNITS))
    for quantity, table in UNITS.items():
        unit = raw.get(quantity, next(iter(table)))
        if not isinstance(unit, str) or unit not in table:
            hint = did_you_mean(unit, table)
            raise ctx.error(f"units.{quantity}", f"unknown unit {unit!r}{hint}; allowed: "
                                                 f"{', '.join(table)}")
        ctx.units[quantity] = unit
        ctx.factor[quantity] = table[unit]


def _resistance(ctx, raw):
    key = "resistance"
    if not isinstance(raw, dict):
        raise ctx.error(key, f"must be a mapping with a 'law' key ({', '.join(_LAWS)}), got "
                             f"{raw!r}")
    if "law" not in raw:
        raise ctx.error(f"{key}.law", f"is required but missing; one of {', '.join(_LAWS)}")
    law = raw["law"]
    if not isinstance(law, str) or law not in _LAWS:
        hint = did_you_mean(law, _LAWS)
        raise ctx.error(f"{key}.law", f"unknown law {law!r}{hint}; allowed: "
                                      f"{', '.join(_LAWS)}")
    allowed, required = _LAWS[law]
    _check_keys(ctx, key, raw, allowed, required)
    if law in ("holtrop", "ittc57"):
        # hull particulars are in their own units (hull.PARTICULAR_UNITS), whatever
        # 'units' says; each bad one is named at its own key, all at once
        problems, kwargs = [], {}
        for k, v in raw.items():
            if k == "law":
                continue
            try:
                if k == "revision" and isinstance(v, (int, float)) and not isinstance(
                        v, bool) and float(v).is_integer():  # YAML reads `revision: 1984`
                    v = str(int(v))  # as a number: the year names the revision either way
                kwargs[k] = v if k in _HOLTROP_TEXT else _number(
                    ctx, f"{key}.{k}", v, fixed_unit=PARTICULAR_UNITS.get(k))
            except ConfigError as exc:
                problems.append(exc)
                kwargs[k] = v  # the hull refuses it too, and that is not said twice
        try:
            curve = (HoltropMennen if law == "holtrop" else Ittc57)(**kwargs)
        except ConfigError:
            raise
        except FuzzyshipError as exc:
            said = {p.key for p in problems}
            found = [ctx.error(f"{key}.{name}" if name else key, text)
                     for name, text in getattr(exc, "arguments", ())]
            problems += [p for p in found if p.key not in said] if found else [
                ctx.error(key, str(exc))]
        if problems:
            raise ConfigError.several(problems)
        return curve
    s, f = ctx.factor["speed"], ctx.factor["force"]
    if law == "power":
        exponent = _number(ctx, f"{key}.exponent", raw["exponent"], positive=True)
        coefficient = _number(ctx, f"{key}.coefficient", raw["coefficient"], positive=True)
        # R [f] = c' * u[s]**l with u[s] = u/s  ->  R [N] = (c' f / s**l) u**l
        try:
            scale = s**exponent
        except OverflowError:
            scale = math.inf
        if not (0.0 < scale < math.inf and math.isfinite(coefficient * f / scale)):
            raise ctx.error(f"{key}.exponent", f"{raw['exponent']!r} is too large: the "
                                               f"coefficient's conversion to SI, "
                                               f"(speed unit)**exponent, leaves the floats")
        with ctx.at(f"{key}.coefficient"):
            return PowerLaw(coefficient * f / scale, exponent)
    if law == "table":
        u = _numbers(ctx, f"{key}.speed", raw["speed"], min_length=3)
        r = _numbers(ctx, f"{key}.force", raw["force"], min_length=3)
        if len(u) != len(r):
            raise ctx.error(f"{key}.force", f"must hold one force per speed: {len(u)} speeds "
                                            f"but {len(r)} forces")
        _increasing(ctx, f"{key}.speed", u, raw["speed"])
        _increasing(ctx, f"{key}.force", r, raw["force"],
                    "increase strictly with speed (a falling resistance has several "
                    "equilibria)")
        with ctx.at(key):
            return TabulatedResistance(np.array(u) * s, np.array(r) * f)
    c = _numbers(ctx, f"{key}.coefficients", raw["coefficients"], min_length=1)
    for i, ck in enumerate(c):
        if ck < 0:
            raise ctx.error(f"{key}.coefficients[{i}]", f"must be >= 0 so that R rises with "
                                                        f"speed, got {raw['coefficients'][i]!r}")
    if not any(ck > 0 for ck in c):
        raise ctx.error(f"{key}.coefficients", f"needs at least one coefficient > 0, got "
                                               f"{raw['coefficients']!r}")
    # c_k [f / s**k] -> SI
    with ctx.at(f"{key}.coefficients"):
        return PolynomialResistance(tuple(ck * f / s**k for k, ck in enumerate(c, 1)))


def _masses(ctx, data, curve):
    """``(mass, added_mass)`` [kg]. From hull particulars (``law: holtrop``) the mass
    defaults to ``rho V`` and ``added_mass: estimate`` is Söding's estimate
    (:func:`fuzzyship.hull.surge_added_mass`)."""
    particulars = isinstance(curve, HoltropMennen)
    # hull particulars declared in a resistance section that is broken (reported there):
    # what needs them is not refused again here
    declared = (curve is None and isinstance(data.get("resistance"), dict)
                and data["resistance"].get("law") == "holtrop")
    mass = added = None
    with ctx.section():
        if "mass" in data:
            mass = _number(ctx, "mass", data["mass"], positive=True) * ctx.factor["mass"]
        elif particulars:
            mass = curve.water_density * curve.displacement
        elif declared:
            pass
        else:
            raise ctx.error("mass", "is required but missing (it may be left out only with "
                                    "law: holtrop, where it is water_density * displacement)")
    with ctx.section():
        raw = data.get("added_mass", 0.0)
        if raw == "estimate" and declared:
            pass
        elif raw == "estimate":
            if not particulars:
                raise ctx.error("added_mass", "'estimate' needs the hull particulars of "
                                              "resistance law: holtrop (displacement and "
                                              "length); give a number [mass] instead")
            added = surge_added_mass(curve.displacement, curve.length, curve.water_density)
        else:
            added = _number(ctx, "added_mass", raw, nonneg=True) * ctx.factor["mass"]
    return mass, added


def _speed_range(ctx, raw, curve):
    lo, hi = _numbers(ctx, "speed_range", raw, length=2)
    if not lo < hi:
        raise ctx.error("speed_range", f"must be [low, high] with low < high, got {raw!r}")
    s = ctx.factor["speed"]
    lo, hi = lo * s, hi * s
    if curve is None:  # a broken resistance section, reported on its own
        return lo, hi
    dlo, dhi = curve.domain
    if lo < dlo or hi > dhi:
        raise ctx.error("speed_range", f"{raw!r} leaves the resistance table's speeds "
                                       f"[{ctx.speed(dlo)}, {ctx.speed(dhi)}]; tables are "
                                       "not extrapolated")
    return lo, hi


def _to_si(values, kinds, s):
    return [p * s if k == "speed" else p / s if k == "inverse" else p
            for p, k in zip(values, kinds, strict=True)]


def _membership(ctx, key, raw):
    _check_keys(ctx, key, raw, ("shape", "params"), ("shape", "params"))
    shape = raw["shape"]
    if not isinstance(shape, str) or shape not in SHAPES:
        hint = did_you_mean(shape, sorted(SHAPES))
        raise ctx.error(f"{key}.shape", f"unknown shape {shape!r}{hint}; allowed: "
                                        f"{', '.join(sorted(SHAPES))}")
    names = SHAPES[shape].param_names
    params = _numbers(ctx, f"{key}.params", raw["params"])
    if len(params) != len(names):
        raise ctx.error(f"{key}.params", f"{shape} needs {len(names)} parameters "
                                         f"({', '.join(names)}), got {len(params)}: "
                                         f"{raw['params']!r}")
    with ctx.at(f"{key}.params"):
        # validate in the file's own units first, so that an error quotes the numbers
        # the user wrote (order and widths do not depend on the unit)
        Membership(shape, tuple(params))
        return Membership(shape, tuple(_to_si(params, PARAM_KIND[shape], ctx.factor["speed"])))


def _support_in_range(ctx, key, mf, speed_range):
    """The regime's support clipped to the range; a compact support must fit in it."""
    lo, hi = speed_range
    s0, s1 = mf.support
    tol = 1e-12 * max(1.0, abs(lo), abs(hi))
    if (math.isfinite(s0) and s0 < lo - tol) or (math.isfinite(s1) and s1 > hi + tol):
        raise ctx.error(f"{key}.params", f"support [{ctx.speed(s0)}, {ctx.speed(s1)}] leaves "
                                         f"speed_range [{ctx.speed(lo)}, {ctx.speed(hi)}]; "
                                         "rules outside the range cannot be bounded")
    a, b = max(s0, lo), min(s1, hi)
    if not a < b:
        raise ctx.error(f"{key}.params", f"support [{ctx.speed(s0)}, {ctx.speed(s1)}] does "
                                         f"not overlap speed_range [{ctx.speed(lo)}, "
                                         f"{ctx.speed(hi)}]")
    return a, b


def _tune_spec(ctx, key, raw, name, mf):
    _check_keys(ctx, key, raw, ("free", "bounds"), ("free",))
    n_params = len(mf.params)
    free = raw["free"]
    if not isinstance(free, list) or not free:
        raise ctx.error(f"{key}.free", f"must be a non-empty list of indices 0..{n_params - 1} "
                                       f"into params, got {free!r}")
    out = []
    for i, f in enumerate(free):
        if isinstance(f, bool) or not isinstance(f, int) or not 0 <= f < n_params:
            raise ctx.error(f"{key}.free[{i}]", f"must be an index 0..{n_params - 1} into "
                                                f"params {list(mf.param_names)}, got {f!r}")
        if f in out:
            raise ctx.error(f"{key}.free[{i}]", f"repeats index {f}: {free!r}")
        out.append(f)
    bounds = raw.get("bounds")
    if bounds is None:
        return TuneSpec(name, tuple(out), None)
    if not isinstance(bounds, list) or len(bounds) != len(out):
        raise ctx.error(f"{key}.bounds", f"must hold one [low, high] pair per free index "
                                         f"({len(out)}), got {bounds!r}")
    kinds = PARAM_KIND[mf.shape]
    s = ctx.factor["speed"]
    pairs = []
    for j, (idx, pair) in enumerate(zip(out, bounds, strict=True)):
        k = f"{key}.bounds[{j}]"
        lo, hi = _numbers(ctx, k, pair, length=2)
        if not lo < hi:
            raise ctx.error(k, f"must be [low, high] with low < high, got {pair!r}")
        lo, hi = _to_si([lo, hi], [kinds[idx]] * 2, s)
        value = mf.params[idx]
        if not lo <= value <= hi:
            shown = _to_file(value, kinds[idx], s)
            raise ctx.error(k, f"{pair!r} must contain the current value of params[{idx}] "
                               f"({mf.param_names[idx]} = {shown!r}), so that tuning "
                               "starts from the model as written")
        pairs.append((lo, hi))
    return TuneSpec(name, tuple(out), tuple(pairs))


def _regimes(ctx, raw, speed_range):
    key = "regimes"
    if not isinstance(raw, list) or not raw:
        raise ctx.error(key, f"must be a non-empty list of regimes "
                             f"(each with {', '.join(_REGIME_KEYS[:2])}), got {raw!r}")
    regimes, specs, names = [], [], {}
    s = ctx.factor["speed"]
    for i, item in enumerate(raw):
        k = f"{key}[{i}]"
        with ctx.section():  # each regime on its own, so all are reported
            _check_keys(ctx, k, item, _REGIME_KEYS, ("name", "membership"))
            name = _string(ctx, f"{k}.name", item["name"])
            if name in names:
                raise ctx.error(f"{k}.name", f"{name!r} is already the name of regimes"
                                             f"[{names[name]}]; regime names must be unique")
            names[name] = i
            mf = _membership(ctx, f"{k}.membership", item["membership"])
            a, b = _support_in_range(ctx, f"{k}.membership", mf, speed_range)
            nodes = None
            if item.get("nodes") is not None:
                given = _numbers(ctx, f"{k}.nodes", item["nodes"], min_length=2)
                _increasing(ctx, f"{k}.nodes", given, item["nodes"])
                nodes = tuple(x * s for x in given)
                ends_ok = (abs(nodes[0] - a) <= 1e-9 * max(1.0, abs(a))
                           and abs(nodes[-1] - b) <= 1e-9 * max(1.0, abs(b)))
                if not ends_ok:
                    raise ctx.error(f"{k}.nodes", f"must run from {ctx.speed(a)} to "
                                                  f"{ctx.speed(b)} (the membership's support "
                                                  f"within the range), got {item['nodes']!r}")
            with ctx.at(k):
                regimes.append(Regime(name, mf, nodes))
            if item.get("tune") is not None:
                specs.append(_tune_spec(ctx, f"{k}.tune", item["tune"], name, mf))
    if len(regimes) < len(raw):  # recorded; the coverage of a partial list means nothing
        return regimes, specs
    _check_coverage(ctx, regimes, speed_range)
    return regimes, specs


def _check_coverage(ctx, regimes, speed_range):
    """The model's one coverage check, with speeds in the file's units."""
    try:
        check_coverage(regimes, speed_range, speed=ctx.speed)
    except FuzzyshipError as exc:
        raise ctx.error(_yaml_key(getattr(exc, "key", None)) or "regimes", str(exc)) from None


def _propeller(ctx, raw):
    from .propulsion import Propeller

    key = "propeller"
    before = len(ctx.problems)
    _check_keys(ctx, key, raw, _PROPELLER_KEYS, ("diameter", "kt"), collect=True)
    kwargs = {}
    # each key on its own, so that all of the section's problems are reported at once
    with ctx.section():
        if "diameter" in raw:
            kwargs["diameter"] = _number(ctx, f"{key}.diameter", raw["diameter"],
                                         positive=True)
    with ctx.section():
        if "kt" in raw:
            kt = _numbers(ctx, f"{key}.kt", raw["kt"], min_length=1)
            if not kt[0] > 0:
                raise ctx.error(f"{key}.kt[0]", f"K_T(0), the bollard thrust coefficient, "
                                                f"must be > 0, got {raw['kt'][0]!r}")
            kwargs["kt"] = tuple(kt)
    for name in ("wake_fraction", "thrust_deduction"):
        with ctx.section():
            if name in raw:
                v = _number(ctx, f"{key}.{name}", raw[name])
                if not 0.0 <= v < 1.0:
                    raise ctx.error(f"{key}.{name}", f"must be in [0, 1), got {raw[name]!r}")
                kwargs[name] = v
    with ctx.section():
        if "water_density" in raw:
            kwargs["water_density"] = _number(ctx, f"{key}.water_density",
                                              raw["water_density"], positive=True)
    with ctx.section():
        if "max_rpm" in raw:
            kwargs["max_shaft_speed"] = rpm_to_rev_per_s(
                _number(ctx, f"{key}.max_rpm", raw["max_rpm"], positive=True)
            )
    if len(ctx.problems) > before:
        return None
    with ctx.at(key):
        return Propeller(**kwargs)


def _interval(ctx, key, name, value, propeller, has_propeller) -> tuple[float, float]:
    """One ``uncertainty:`` interval ``(low, high)`` [SI], checked."""
    k = f"{key}.{name}"
    quantity = UNCERTAINTY_QUANTITIES[name]
    unit = f" [{ctx.units[quantity]}]" if quantity else ""
    if not isinstance(value, list) or len(value) != 2:
        raise ctx.error(k, f"must be an interval [low, high]{unit}, a list of exactly 2 "
                           f"numbers such as [1.0, 2.0], got {type(value).__name__} "
                           f"{value!r}")
    low, high = _numbers(ctx, k, value, length=2)
    if not low <= high:
        raise ctx.error(k, f"must be [low, high] with low <= high, got {value!r}")
    if name in ("resistance_factor", "mass") and not low > 0:
        what = ("a factor on the resistance R(u)" if name == "resistance_factor" else
                "the total mass, added mass included")
        raise ctx.error(k, f"must be > 0 at both ends ({what}), got {value!r}")
    if name in ("wake_fraction", "thrust_deduction"):
        if propeller is None and not has_propeller:
            raise ctx.error(k, "needs a 'propeller' section: the wake fraction and the "
                               "thrust deduction act on a propeller's thrust; add one "
                               "or remove this key")
        if not (0.0 <= low and high < 1.0):
            raise ctx.error(k, f"must lie in [0, 1), got {value!r}")
    factor = ctx.factor[quantity] if quantity else 1.0
    return low * factor, high * factor


def _uncertainty(ctx, raw, speed_range, propeller, has_propeller=False):
    """The ``uncertainty:`` section as an :class:`~fuzzyship.uncertainty.Uncertainty` [SI].

    Each key is a ``[low, high]`` list in the file's units. The combinations the
    worst-case argument does not cover (docs/uncertainty.md §6) are refused here, with
    the numbers the file wrote. ``has_propeller``: the file has a propeller section,
    even if it is broken (then ``propeller`` is None and its own errors are reported).
    """
    key = "uncertainty"
    before = len(ctx.problems)
    _check_keys(ctx, key, raw, tuple(UNCERTAINTY_KEYS), collect=True)
    intervals = {}
    for name, value in raw.items():
        if name in UNCERTAINTY_KEYS:
            with ctx.section():  # every interval checked: all problems at once
                intervals[name] = _interval(ctx, key, name, value, propeller, has_propeller)
    if len(ctx.problems) > before:
        return None
    if "current" in intervals and speed_range[0] >= 0.0 and intervals["current"][1] > 0.0:
        raise ctx.error(f"{key}.current", (
            f"{raw['current']!r} allows a current above 0, which makes the speed through "
            f"the water u - u_c negative near rest, but speed_range starts at "
            f"{ctx.speed(speed_range[0])} (no astern range, where no line bounds R): bound "
            "the current by 0 from above, or add an astern regime below 0"))
    if propeller is not None and propeller.degree > 1:
        for name in ("wake_fraction", "current"):
            if name in intervals:
                raise ctx.error(f"{key}.{name}", (
                    f"needs a propeller with a linear K_T (propeller.kt of 2 coefficients), "
                    f"so that the thrust is monotone in the inflow; propeller.kt has "
                    f"{len(propeller.kt)} coefficients"))
    with ctx.at(key):
        return Uncertainty(**intervals)


def _manoeuvres(ctx, raw, speed_range, propeller, has_propeller=False):
    """The ``manoeuvres:`` list, each checked on its own (all problems at once).
    ``speed_range`` None (a broken section) skips the start-speed check;
    ``has_propeller`` as for :func:`_uncertainty`."""
    key = "manoeuvres"
    if not isinstance(raw, list) or not raw:
        raise ctx.error(key, f"must be a non-empty list of manoeuvres (each with name, thrust "
                             f"or rpm, times, u0, duration), got {raw!r}")
    out, names = [], {}
    before = len(ctx.problems)
    for i, item in enumerate(raw):
        with ctx.section():
            made = _manoeuvre(ctx, f"{key}[{i}]", i, item, names, speed_range, propeller,
                              has_propeller)
            if made is not None:
                out.append(made)
    if len(ctx.problems) > before:
        return ()
    return tuple(out)


def _manoeuvre(ctx, k, i, item, names, speed_range, propeller, has_propeller):
    """One manoeuvre, every key checked (None if any is wrong)."""
    before = len(ctx.problems)
    _check_keys(ctx, k, item, _MANOEUVRE_KEYS, ("name", "times", "u0", "duration"),
                collect=True)
    name = None
    with ctx.section():
        if "name" in item:
            name = _string(ctx, f"{k}.name", item["name"])
            if name in names:
                raise ctx.error(f"{k}.name", f"{name!r} is already the name of manoeuvres"
                                             f"[{names[name]}]; names must be unique")
            names[name] = i
    kind = None
    with ctx.section():
        if ("thrust" in item) == ("rpm" in item):
            raise ctx.error(k, f"needs exactly one of 'thrust' [{ctx.units['force']}] and "
                               f"'rpm' [rev/min], got keys {list(item)}")
        kind = "thrust" if "thrust" in item else "rpm"
        if kind == "rpm" and propeller is None:
            kind = None
            if not has_propeller:
                raise ctx.error(f"{k}.rpm", "needs a 'propeller' section to turn rpm into "
                                            "thrust; give 'thrust' instead or add a propeller")
    times = None
    with ctx.section():
        if "times" in item:
            times = _numbers(ctx, f"{k}.times", item["times"], min_length=1)
            if times[0] < 0:
                raise ctx.error(f"{k}.times[0]", f"must be >= 0 s, got {item['times'][0]!r}")
            _increasing(ctx, f"{k}.times", times, item["times"],
                        "not decrease (a time given twice is a jump)", strict=False)
            for j in range(2, len(times)):
                if times[j] == times[j - 2]:
                    raise ctx.error(f"{k}.times[{j}]", f"{item['times'][j]!r} s appears "
                                                       "three times; a jump repeats a time once")
    values = None
    with ctx.section():
        if kind is not None and times is not None:
            values = _numbers(ctx, f"{k}.{kind}", item[kind], length=len(times))
            if kind == "rpm" and propeller.max_shaft_speed is not None:
                top = rev_per_s_to_rpm(propeller.max_shaft_speed)
                for j, v in enumerate(values):
                    if abs(v) > top * (1 + 1e-12):
                        raise ctx.error(f"{k}.rpm[{j}]", f"{item['rpm'][j]!r} rev/min exceeds "
                                                         f"propeller.max_rpm = {top:.10g}")
            if kind == "thrust":
                values = [v * ctx.factor["force"] for v in values]
            else:  # the Python API is SI: the programme in rev/s
                values = [rpm_to_rev_per_s(v) for v in values]
    duration = u0 = None
    with ctx.section():
        if "duration" in item:
            duration = _number(ctx, f"{k}.duration", item["duration"], positive=True)
    with ctx.section():
        if "u0" in item:
            u0 = _number(ctx, f"{k}.u0", item["u0"]) * ctx.factor["speed"]
            if speed_range is not None and not speed_range[0] <= u0 <= speed_range[1]:
                lo, hi = speed_range
                raise ctx.error(f"{k}.u0", f"{item['u0']!r} is outside speed_range "
                                           f"[{ctx.speed(lo)}, {ctx.speed(hi)}]")
    with ctx.section():
        if times is not None and duration is not None and times[-1] > duration:
            j = len(times) - 1
            raise ctx.error(f"{k}.times[{j}]", f"{item['times'][j]!r} s is after the "
                                               f"manoeuvre's end, duration = "
                                               f"{item['duration']!r} s; it would never act")
    if len(ctx.problems) > before or values is None:
        return None
    with ctx.at(k):
        return Manoeuvre(name, "thrust" if kind == "thrust" else "shaft_speed",
                         tuple(times), tuple(values), u0, duration)


# SurgeModel's argument names where the YAML key differs
_YAML_KEYS = {"curve": "resistance"}


def _yaml_key(key):
    """The YAML key path of a :class:`SurgeModel` argument path (``exc.key``)."""
    if key is None:
        return None
    head, dot, rest = key.partition(".")
    key = _YAML_KEYS.get(head, head) + dot + rest
    if re.fullmatch(r"regimes\[\d+\]\.membership", key):
        key += ".params"
    return key


def model_from_dict(data: dict, *, file=None) -> LoadedConfig:
    """Validate a config mapping and build the model; ``file`` only names errors.

    Returns
    -------
    LoadedConfig
        The model with the file's tune specs and manoeuvres, all in SI units.

    Raises
    ------
    ConfigError
        For every problem, naming the file, the key path, the value and what is allowed.

    Warns
    -----
    UnitsWarning
        For each of :func:`unit_questions`, naming the file: numbers that look like a
        slip of units.
    """
    ctx = _Context(file)
    _check_keys(ctx, None, data, _TOP_KEYS, (), collect=True)
    missing = [k for k in _REQUIRED if k not in data]
    ctx.problems += [ctx.error(k, "is required but missing") for k in missing]
    name, source = "ship", None
    with ctx.section():
        name = _string(ctx, "name", data["name"]) if "name" in data else "ship"
    with ctx.section():
        source = _string(ctx, "source", data["source"]) if "source" in data else None
    # every section is checked and what depends on a bad one skipped; but numbers in
    # the file's units mean nothing until the units are known
    try:
        _units(ctx, data)
    except ConfigError as exc:
        ctx.problems.append(exc)
        ctx.raise_problems()
    curve = speed_range = tol = propeller = uncertainty = None
    regimes, specs = [], []
    mass = added = None
    with ctx.section():
        if "resistance" in data:
            curve = _resistance(ctx, data["resistance"])
    with ctx.section():
        if "mass" in data or curve is not None:
            mass, added = _masses(ctx, data, curve)
    with ctx.section():
        # without a curve (a broken resistance) the range is still checked, and so are
        # the regimes and manoeuvres that need it; only the table's domain is not
        if "speed_range" in data:
            speed_range = _speed_range(ctx, data["speed_range"], curve)
    with ctx.section():
        if "tolerance" in data:
            tol = _number(ctx, "tolerance", data["tolerance"], positive=True) * ctx.factor["speed"]
    with ctx.section():
        if speed_range is not None and "regimes" in data:
            regimes, specs = _regimes(ctx, data["regimes"], speed_range)
    has_propeller = data.get("propeller") is not None
    with ctx.section():
        if has_propeller:
            propeller = _propeller(ctx, data["propeller"])
    with ctx.section():
        if data.get("uncertainty") is not None and speed_range is not None:
            uncertainty = _uncertainty(ctx, data["uncertainty"], speed_range, propeller,
                                       has_propeller)
    manoeuvres = ()
    with ctx.section():
        # checked with the others, so that their problems come with the rest
        if data.get("manoeuvres") is not None:
            manoeuvres = _manoeuvres(ctx, data["manoeuvres"], speed_range, propeller,
                                     has_propeller)
    ctx.raise_problems()
    try:
        model = SurgeModel(
            mass=mass,
            added_mass=added,
            curve=curve,
            speed_range=speed_range,
            tolerance=tol,
            regimes=regimes,
            name=name,
            propeller=propeller,
            uncertainty=uncertainty,
        )
    except FuzzyshipError as exc:
        key = _yaml_key(getattr(exc, "key", None)) or "regimes"
        raise ctx.error(key, str(exc) + ctx.si_note) from None
    questions = unit_questions(model, ctx.units)
    where = f"{ctx.file}: " if ctx.file else ""
    for question in questions:
        warn_at_caller(where + question, UnitsWarning)
    return LoadedConfig(model, tuple(specs), manoeuvres, source, dict(ctx.units), ctx.file,
                        questions)


#: Coasting lengths ``L = m u^2 / R(u)`` [m] outside which :func:`unit_questions` asks
#: about the units: about 3 m for a model boat (CyberShip II), 3.4 km for the container
#: ship and 17 km for the largest tanker ever built; the paper's unit-mass example has
#: 1 m. A slip of a factor 1000 in the mass or the force moves L by that factor.
COASTING_LENGTH_SPAN = (0.05, 100_000.0)

#: A mass [kg] from which a model is a vessel, not a model boat or a mathematical
#: example, and the shortest coasting length [m] such a vessel has: a 10 t boat coasts
#: about 100 m, a ship kilometres, and tonnes written as kg leave it a few metres.
VESSEL_MASS = 1.0e4
VESSEL_COASTING_LENGTH = 20.0

#: Resistance at the top speed, in rigid-body weights ``m g`` [-], above which
#: :func:`unit_questions` asks about the units, for a hull of at least
#: :data:`HULL_MASS`: planing hulls reach about 0.25 at their hump, ships 0.005 to 0.03;
#: tonnes written as kg make a ship's 5 to 30.
DRAG_TO_WEIGHT = 1.0

#: The mass [kg] below which the drag is not compared with the weight: the paper's
#: unit-mass example (1 kg, 1.6 weights) is a mathematical one, not a hull.
HULL_MASS = 5.0

#: The span [-] of mass over a Holtrop-Mennen hull's displacement mass ``rho V`` inside
#: which :func:`unit_questions` asks nothing: by Archimedes the two are equal, and a
#: mass given apart from the displacement may differ by a loading condition.
DISPLACEMENT_MASS_SPAN = (0.8, 1.25)


def shown_in(units, quantity: str, si_value: float, fmt: str = ".6g") -> str:
    """A value in a file's unit with the SI value beside it: ``'8.262 knots (= 4.25
    m/s)'``, or ``'4.25 m/s'`` when the file's unit is SI.

    Parameters
    ----------
    units : mapping
        Unit names by quantity, as :attr:`LoadedConfig.units` (missing ones are SI).
    quantity : {'speed', 'mass', 'force'}
    si_value : float
        The value in SI: [m/s], [kg] or [N].
    fmt : str
        The format of both numbers.

    Raises
    ------
    ParameterError
        An unknown quantity, or a unit name :data:`UNITS` does not list for it.
    """
    if quantity not in UNITS:
        raise ParameterError(f"quantity must be one of {join(UNITS)}, got {quantity!r}")
    table = UNITS[quantity]
    si_name = next(iter(table))
    name = units.get(quantity, si_name)
    if name not in table:
        raise ParameterError(f"units[{quantity!r}] must be one of {join(table)}, got {name!r}")
    factor = float(table[name])
    shown = f"{si_value / factor:{fmt}} {name}"
    return shown if factor == 1.0 else f"{shown} (= {si_value:{fmt}} {si_name})"


def unit_questions(model: SurgeModel, units=None) -> tuple[str, ...]:
    """What a model's numbers ask about the units they were given in.

    No check can see a number's unit, so a mass in tonnes written as kg, or a force in N
    under ``units: {force: kN}``, builds a model without a word. Such a slip moves the
    ratio of mass to resistance by a factor of 1000, and physical checks look for
    that, at the speed of the range farthest from rest, ``u`` (the top speed, or the
    astern end of a range below zero):

    * the coasting length ``L = m u^2 / |R(u)|``, the distance over which a coasting
      hull with quadratic resistance loses a factor e of its speed, outside
      :data:`COASTING_LENGTH_SPAN`;
    * a vessel of at least :data:`VESSEL_MASS` with ``L`` below
      :data:`VESSEL_COASTING_LENGTH`;
    * a hull of at least :data:`HULL_MASS` with ``|R(u)|`` above :data:`DRAG_TO_WEIGHT`
      times its rigid-body weight;
    * for a :class:`~fuzzyship.hull.HoltropMennen` curve, a mass outside
      :data:`DISPLACEMENT_MASS_SPAN` times its displacement mass ``rho V`` (a floating
      hull's mass is what it displaces); with a hull curve the questions also name the
      hull's particulars, and when the mass matches ``rho V`` they point at them alone.

    They use the resistance curve itself, not the blend, and catch a factor 1000 on
    every ship we tried (tankers at berthing speeds, tugs, planing boats, the shipped
    configs) but not every slip: a model boat made 1000 times heavier (its mass in kg
    read as tonnes, or its resistance in kN read as N) looks like a ship.
    :func:`model_from_dict` (and so :func:`load_model`) warns with each
    (:class:`~fuzzyship.errors.UnitsWarning`); ``fuzzyship check`` prints them.

    Parameters
    ----------
    model : SurgeModel
    units : mapping, optional
        The unit names the numbers were given in, as :attr:`LoadedConfig.units`
        (default SI): the questions are asked in them.

    Returns
    -------
    tuple of str
        One sentence per question, empty when nothing looks wrong.

    Raises
    ------
    ParameterError
        ``model`` is not a :class:`~fuzzyship.model.SurgeModel`, or ``units`` names a
        unit :data:`UNITS` does not list.
    """
    if not isinstance(model, SurgeModel):
        raise ParameterError(f"model must be a SurgeModel, got {type(model).__name__}")
    units = {} if units is None else dict(units)
    for quantity in units:  # refused here, not in the middle of a sentence
        shown_in(units, quantity, 1.0)
    lo, hi = model.speed_range
    u = hi if abs(hi) >= abs(lo) else lo
    drag = abs(float(model.curve(u))) if u != 0 else 0.0
    if not drag > 0 or not math.isfinite(drag):
        return ()
    mass, total = float(model.mass), float(model.total_mass)
    length = total * u * u / drag
    at = f"at u = {shown_in(units, 'speed', u, '.4g')}"
    hull = isinstance(model.curve, (HoltropMennen, Ittc57))
    heavy = _slip_hint(units, heavy=True, resistance_in_file=not hull)
    light = _slip_hint(units, heavy=False, resistance_in_file=not hull)
    questions = []
    if hull:
        # the resistance comes from particulars in fixed units: a slip there looks the same
        particulars = ("a hull particular in the wrong unit (each has a fixed unit: "
                       "fuzzyship.hull.PARTICULAR_UNITS)")
        displaced = float(model.curve.mass) if isinstance(model.curve, HoltropMennen) else None
        questions += _displacement_questions(units, mass, displaced)
        low, high = DISPLACEMENT_MASS_SPAN
        if displaced is not None and low <= mass / displaced <= high:
            heavy = light = f"is it {particulars}?"  # the mass is the hull's
        else:
            heavy, light = (f"{hint[:-1]}, or {particulars}?" if hint.endswith("?") else
                            f"{hint}, or look for {particulars}" for hint in (heavy, light))
    shortest, longest = COASTING_LENGTH_SPAN
    if length > longest or length < shortest:
        questions.append(
            f"mass: the coasting length m u^2/R(u) {at} is {length:.3g} m, outside the "
            f"{shortest:g} m to {longest / 1000:g} km of model boats and ships (a ship's is "
            f"kilometres): {heavy if length > longest else light}")
    elif mass >= VESSEL_MASS and length < VESSEL_COASTING_LENGTH:
        questions.append(
            f"mass: the coasting length m u^2/R(u) {at} is {length:.3g} m, short for a "
            f"vessel of {shown_in(units, 'mass', mass, '.4g')} (a 10 t boat's is about "
            f"100 m, a ship's kilometres): {light}")
    weight = mass * GRAVITY  # the rigid body's, without the added mass
    if mass >= HULL_MASS and drag > DRAG_TO_WEIGHT * weight:
        questions.append(
            f"resistance: R(u) {at} is {shown_in(units, 'force', drag, '.4g')}, "
            f"{drag / weight:.3g} times the ship's weight "
            f"({shown_in(units, 'force', weight, '.4g')}, the rigid-body mass times g); "
            f"no hull's drag comes near its weight (planing hulls reach about a quarter "
            f"of it, ships a few hundredths): {light}")
    return tuple(questions)


def _displacement_questions(units, mass: float, displaced: float | None) -> list[str]:
    """The question about a ``mass`` [kg] outside :data:`DISPLACEMENT_MASS_SPAN` times a
    hull's displacement mass ``displaced`` [kg] (none without one)."""
    low, high = DISPLACEMENT_MASS_SPAN
    if displaced is None or low <= mass / displaced <= high:
        return []
    ratio = mass / displaced
    mass_unit = units.get("mass", "kg")
    # a factor 1000 is a unit; anything else, a wrong number
    if low <= ratio * 1e3 <= high and mass_unit == "kg":
        slip = "is it a mass in tonnes given as kg, or is the displacement off?"
    elif low <= ratio / 1e3 <= high and mass_unit != "kg":
        slip = (f"is it a mass in kg given under units: {{mass: {mass_unit}}}, or is the "
                "displacement off?")
    elif low <= ratio * 1e3 <= high or low <= ratio / 1e3 <= high:
        slip = "is the mass's unit or the displacement off?"
    else:
        slip = "is the mass or the displacement off?"
    return [f"mass: {shown_in(units, 'mass', mass, '.4g')} is {ratio:.3g} times the hull's "
            f"displacement mass rho V = {shown_in(units, 'mass', displaced, '.4g')} "
            "(resistance.displacement times its water_density), and a floating hull's "
            f"mass is what it displaces: {slip}"]


def _slip_hint(units, heavy: bool, resistance_in_file: bool = True) -> str:
    """The slips, in the file's declared units, that make a ship look ``heavy`` for its
    resistance (or light); a hull law's resistance has no number in the file, so no
    force unit to slip (``resistance_in_file`` False)."""
    mass_unit = units.get("mass", "kg")
    force_unit = units.get("force", "N") if resistance_in_file else None
    if heavy:
        slips = ([f"a mass in kg given under units: {{mass: {mass_unit}}}"]
                 if mass_unit != "kg" else [])
        slips += ["the resistance in kN given as N"] if force_unit == "N" else []
    else:
        slips = ["a mass in tonnes given as kg"] if mass_unit == "kg" else []
        slips += ([f"the resistance in N given under units: {{force: {force_unit}}}"]
                  if force_unit not in ("N", None) else [])
    if not slips:
        return ("check the units of the mass and of the resistance" if resistance_in_file
                else "check the unit of the mass")
    return "is " + " or ".join(slips) + "?"


def _load_without_unit_questions(data: dict, *, file=None) -> LoadedConfig:
    """:func:`model_from_dict` for a file the writers read back or copy from: its unit
    questions were asked when the user loaded it, and the written file is the same
    ship, so they are not asked again."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnitsWarning)
        return model_from_dict(data, file=file)


def load(path) -> LoadedConfig:
    """Load and validate a YAML config: the model, its tune specs and manoeuvres (a
    :class:`LoadedConfig`), with a :class:`~fuzzyship.errors.UnitsWarning` for each of
    :func:`unit_questions`."""
    return model_from_dict(load_config(path), file=path)


def as_model(model, name: str = "model") -> SurgeModel:
    """``model`` itself, or the model of the YAML config at that path (:func:`load_model`):
    what the plant exports (``to_casadi``, ``to_nlsys``, the envs) take.

    Raises
    ------
    ParameterError
        For anything else, naming ``name``.
    """
    if isinstance(model, SurgeModel):
        return model
    if isinstance(model, (str, os.PathLike)):
        return load_model(model)
    raise ParameterError(
        f"{name} must be a fuzzyship.SurgeModel or the path of a YAML config, got {model!r}")


def load_model(path) -> SurgeModel:
    """Load and validate a YAML config into a :class:`~fuzzyship.model.SurgeModel`.

    Parameters
    ----------
    path : str or path-like
        The YAML config file.

    Returns
    -------
    SurgeModel
        In SI units whatever the file's ``units:`` say (kg, m/s, N): the model keeps
        no file units; :func:`load` returns them too (``LoadedConfig.units``), for
        showing results in them.

    Raises
    ------
    ConfigError
        Naming the file, the key path, the value and what is allowed.
    ParameterError
        ``path`` is not a str or path-like (a mapping: use :func:`model_from_dict`).

    Warns
    -----
    UnitsWarning
        For each of :func:`unit_questions`: numbers that look like a slip of units.
    """
    return load(path).model


# -- writing --------------------------------------------------------------------------


def _exact_inverse(x: float, value: float, forward) -> float:
    """``x``, or a float a few ulps from it, with ``forward(result) == value`` if there
    is one, so that a written file reads back bit for bit (else ``x`` itself)."""
    x = float(x)
    if forward(x) == value:
        return x
    for direction in (math.inf, -math.inf):
        y = x
        for _ in range(4):
            y = math.nextafter(y, direction)
            if forward(y) == value:
                return y
    return x


def _to_file(value: float, kind: str, s: float) -> float:
    """A value in SI as the file writes it: the inverse of :func:`_to_si`."""
    value = float(value)
    if s == 1.0 or kind == "none":
        return value
    if kind == "speed":
        return _exact_inverse(value / s, value, lambda y: y * s)
    return _exact_inverse(value * s, value, lambda y: y / s)


def model_to_dict(model: SurgeModel, *, source: str | None = None) -> dict:
    """The config mapping of ``model`` in SI units, of plain Python objects.

    Floats are written with ``repr``, so :func:`model_from_dict` rebuilds the same
    numbers. Raises :class:`ConfigError` for a curve that has no YAML form (a plain
    callable).
    """
    curve = model.curve
    if isinstance(curve, PowerLaw):
        resistance = {"law": "power", "coefficient": float(curve.coefficient),
                      "exponent": float(curve.exponent)}
    elif isinstance(curve, PolynomialResistance):
        resistance = {"law": "polynomial", "coefficients": [float(c) for c in curve.coefficients]}
    elif isinstance(curve, TabulatedResistance):
        resistance = {"law": "table", "speed": curve.speed.tolist(), "force": curve.force.tolist()}
    elif isinstance(curve, (HoltropMennen, Ittc57)):
        resistance = {"law": "holtrop" if isinstance(curve, HoltropMennen) else "ittc57"}
        for f in dataclasses.fields(curve):
            if not f.init:
                continue
            value = getattr(curve, f.name)
            if value is not None and value != f.default:
                resistance[f.name] = value if isinstance(value, str) else float(value)
    else:
        raise ConfigError(
            f"a {type(curve).__name__} cannot be written to YAML; use a power law, a "
            "polynomial or a table", key="resistance",
        )
    data = {"name": model.name}
    if source:
        data["source"] = source
    data.update(
        {
            "mass": float(model.mass),
            "added_mass": float(model.added_mass),
            "resistance": resistance,
            "speed_range": [float(x) for x in model.speed_range],
            "tolerance": float(model.tolerance),
            "regimes": [],
        }
    )
    for r in model.regimes:
        item = {"name": r.name, "membership": {"shape": r.membership.shape,
                                               "params": [float(p) for p in r.membership.params]}}
        if r.nodes is not None:
            item["nodes"] = [float(x) for x in r.nodes]
        data["regimes"].append(item)
    p = model.propeller
    if p is not None:
        data["propeller"] = {
            "diameter": float(p.diameter),
            "kt": [float(k) for k in p.kt],
            "wake_fraction": float(p.wake_fraction),
            "thrust_deduction": float(p.thrust_deduction),
            "water_density": float(p.water_density),
        }
        if p.max_shaft_speed is not None:
            n = float(p.max_shaft_speed)
            data["propeller"]["max_rpm"] = _exact_inverse(rev_per_s_to_rpm(n), n,
                                                          rpm_to_rev_per_s)
    unc = model.uncertainty
    if unc is not None:
        section = {}
        for name in UNCERTAINTY_KEYS:
            interval = getattr(unc, name)
            if interval is None:
                continue
            if np.ndim(interval[0]) or np.ndim(interval[1]):
                raise ConfigError(
                    f"per-scenario intervals (one [low, high] per scenario) cannot be "
                    f"written to YAML; give {name} as one interval", key=f"uncertainty.{name}",
                )
            section[name] = [float(interval[0]), float(interval[1])]
        data["uncertainty"] = section
    return data


def _dump(data, y: YAML | None = None) -> str:
    stream = io.StringIO()
    if y is None:
        y = _safe_yaml()
        y.default_flow_style = None  # lists of numbers on one line, mappings in blocks
        y.width = 4096
        y.representer.sort_base_mapping_type_on_output = False  # keep the schema's order
    y.dump(data, stream)
    return stream.getvalue()


def save_model(model: SurgeModel, path, *, source: str | None = None) -> Path:
    """Write ``model`` as a YAML config in SI units; :func:`load_model` reads it back
    to the same model (same floats, memberships, nodes, curve, propeller and
    uncertainty intervals).

    The model alone: a model loaded from a file does not carry that file's ``units:``,
    comments, ``tune:`` or ``manoeuvres:``, so they are not written (``fuzzyship
    simulate`` then runs the standard manoeuvres). To change a file and keep the rest
    of it, edit it with :func:`write_tuned` or :func:`write_fitted`.

    Parameters
    ----------
    model : SurgeModel
        The model to write.
    path : str or path-like
        Output file; overwritten if it exists.
    source : str, optional
        A citation of where the model came from, written as the ``source:`` key.

    Returns
    -------
    Path
    """
    path = Path(path)
    text = _dump(model_to_dict(model, source=source))
    path.write_text(
        "# fuzzyship surge model, SI units: speeds [m/s], mass [kg], force [N]\n" + text,
        encoding="utf-8",
    )
    return path


# -- rewritten files: the user's text with only the new numbers replaced ----------------
# Edits are made on the text, at the positions ruamel.yaml's composer reports, so that
# everything else (comments, indentation, spelling, order) stays byte for byte.


def _compose(text):
    return YAML().compose(text)


def _mapping_get(node, key):
    if not isinstance(node, MappingNode):
        return None, None
    for k, v in node.value:
        if isinstance(k, ScalarNode) and k.value == key:
            return k, v
    return None, None


def _last_leaf(node):
    """The last scalar or flow collection under ``node``: its end mark is where its
    text ends (a block collection's end mark is the start of the next token)."""
    while isinstance(node, (MappingNode, SequenceNode)) and not node.flow_style:
        if not node.value:
            break
        last = node.value[-1]
        node = last[1] if isinstance(node, MappingNode) else last
    return node


def _format(x: float) -> str:
    return repr(float(x))


def _sequence_edits(ctx, key, seq_node, new_values, old_values):
    """Edits that replace the numbers of a YAML sequence item by item (any style)."""
    if not isinstance(seq_node, SequenceNode):
        raise ctx.error(key, "must be a list to be rewritten")
    if len(seq_node.value) != len(new_values):
        if seq_node.flow_style:
            text = "[" + ", ".join(_format(v) for v in new_values) + "]"
            return [(seq_node.start_mark.index, seq_node.end_mark.index, text)]
        raise ctx.error(key, f"holds {len(seq_node.value)} items in block style but the tuned"
                             f" model has {len(new_values)}; write it as [a, b, ...] first")
    edits = []
    for item, new, old in zip(seq_node.value, new_values, old_values, strict=True):
        if new != old:  # untouched numbers keep the user's spelling
            edits.append((item.start_mark.index, item.end_mark.index, _format(new)))
    return edits


def _apply(text, edits) -> str:
    for start, end, new_text in sorted(edits, reverse=True):
        text = text[:start] + new_text + text[end:]
    return text


def _write_checked(output, text, check) -> Path:
    """Write ``text`` to ``output`` once it loads back and ``check(model, ctx)`` passes."""
    output = Path(output)
    ctx = _Context(output)
    written = _load_without_unit_questions(_parse(text, ctx), file=output).model
    check(written, ctx)
    output.write_text(text, encoding="utf-8")
    return output


def write_tuned(source, output, tuned: SurgeModel) -> Path:
    """Write ``tuned`` as an edit of the YAML file ``source``.

    Comments, key order, spelling of untouched numbers and units stay as the user
    wrote them; only membership ``params`` (and rule ``nodes``, when the tuned model
    has them) that changed are replaced, converted back to the file's units. The new
    text is checked to load back to ``tuned`` before it is written.

    Raises
    ------
    ConfigError
        If ``source`` does not describe the regimes of ``tuned`` (names, shapes), or
        the edited text would not load back to ``tuned``.
    """
    ctx = _Context(source)
    text = _read_text(source, ctx)
    original = _load_without_unit_questions(load_config(source), file=source)
    s = UNITS["speed"][original.units["speed"]]
    root = _compose(text)
    _, regimes_node = _mapping_get(root, "regimes")
    old_regimes = original.model.regimes
    if (not isinstance(regimes_node, SequenceNode)
            or len(regimes_node.value) != len(tuned.regimes)):
        raise ctx.error("regimes", f"has {len(old_regimes)} regimes but the tuned model has "
                                   f"{len(tuned.regimes)}")
    edits = []  # (start, end, replacement)
    pairs = zip(regimes_node.value, old_regimes, tuned.regimes, strict=True)
    for i, (node, old, new) in enumerate(pairs):
        k = f"regimes[{i}]"
        if old.name != new.name or old.membership.shape != new.membership.shape:
            raise ctx.error(k, f"is {old.name!r} ({old.membership.shape}) in the file but "
                               f"{new.name!r} ({new.membership.shape}) in the tuned model")
        _, mf_node = _mapping_get(node, "membership")
        _, params_node = _mapping_get(mf_node, "params")
        kinds = PARAM_KIND[new.membership.shape]
        edits += _sequence_edits(
            ctx, f"{k}.membership.params", params_node,
            [_to_file(p, kd, s) for p, kd in zip(new.membership.params, kinds, strict=True)],
            [_to_file(p, kd, s) for p, kd in zip(old.membership.params, kinds, strict=True)],
        )
        if new.nodes is None:
            if old.nodes is not None:
                raise ctx.error(f"{k}.nodes", "is in the file but the tuned model has none")
            continue
        nodes = [_to_file(x, "speed", s) for x in new.nodes]
        _, nodes_node = _mapping_get(node, "nodes")
        if nodes_node is not None and old.nodes is not None:
            edits += _sequence_edits(ctx, f"{k}.nodes", nodes_node, nodes,
                                     [_to_file(x, "speed", s) for x in old.nodes])
        elif node.flow_style:  # {name: ..., membership: {...}}: one more key inside
            text_nodes = f", nodes: [{', '.join(_format(x) for x in nodes)}]"
            edits.append((node.end_mark.index - 1, node.end_mark.index - 1, text_nodes))
        else:
            # a new key on its own line after the regime's last line, at its indentation
            edits.append(_new_line_after(text, node, f"nodes: [{', '.join(map(_format, nodes))}]"))

    def check(written, check_ctx):
        for i, (a, b) in enumerate(zip(written.regimes, tuned.regimes, strict=True)):
            same = np.allclose(a.membership.params, b.membership.params, rtol=1e-12,
                               atol=1e-15)
            if a.nodes is not None or b.nodes is not None:
                same &= (a.nodes is not None and b.nodes is not None
                         and np.allclose(a.nodes, b.nodes, rtol=1e-12, atol=1e-15))
            if not same:  # pragma: no cover - a bug, not a user error
                raise check_ctx.error(f"regimes[{i}]", "the edited file does not read back "
                                                       "to the tuned model; nothing was written")

    return _write_checked(output, _apply(text, edits), check)


def _new_line_after(text, node, line):
    """An edit adding ``line`` as a key of the block mapping ``node``, after its last
    line and at its indentation."""
    first_key = node.value[0][0]
    end = _last_leaf(node).end_mark.index
    line_end = text.find("\n", end)
    line_end = len(text) if line_end < 0 else line_end
    return (line_end, line_end, f"\n{' ' * first_key.start_mark.column}{line}")


def write_fitted(source, output, fit) -> Path:
    """Write the YAML file ``source`` with the resistance and mass of a trial fit.

    Parameters
    ----------
    source, output : path
        The config the fit started from, and where to write the result (may be the
        same file).
    fit : fuzzyship.fit.TrialFit
        Its ``curve`` (a power law or a polynomial) replaces the ``resistance:`` block;
        its total ``mass`` [kg], less the file's ``added_mass``, replaces ``mass:``.
        Both are written in the file's units. Every other key and comment stays as it
        was, byte for byte; the new block carries a comment naming the fit.

    Raises
    ------
    ConfigError
        If the fitted mass is not above the file's added mass, the curve has no YAML
        form, or the result would not load back to the fitted curve and mass.
    """
    ctx = _Context(source)
    text = _read_text(source, ctx)
    original = _load_without_unit_questions(load_config(source), file=source)
    model = original.model
    s, f, m = (UNITS[q][original.units[q]] for q in ("speed", "force", "mass"))
    curve = fit.curve
    errors = getattr(fit, "standard_errors", {}) or {}
    if isinstance(curve, PowerLaw):
        ell = _to_error(curve.exponent, errors.get("exponent"))
        scale = s**curve.exponent / f  # [N (s/m)^l] -> the file's units
        coef_error = errors.get("coefficient", 0.0) * scale
        if "coefficient" in errors and hasattr(fit, "covariance"):
            from .fit import parameter_in_units  # the table's error, the exponent's share in

            coef_error = parameter_in_units(fit, "coefficient", s, f, m)[1]
        coef = _to_error(curve.coefficient * scale, coef_error)
        law = "power"
        values = {"coefficient": coef, "exponent": ell}
        written_curve = PowerLaw(float(coef) * f / s ** float(ell), float(ell))
    elif isinstance(curve, PolynomialResistance):
        coefs = [_to_error(c * s**k / f, errors.get(f"c{k}", 0.0) * s**k / f)
                 for k, c in enumerate(curve.coefficients, 1)]
        law = "polynomial"
        values = {"coefficients": coefs}
        written_curve = PolynomialResistance([float(c) * f / s**k
                                              for k, c in enumerate(coefs, 1)])
    else:
        raise ctx.error("resistance", f"a fitted {type(curve).__name__} has no YAML form; "
                                      "fit a power law or a polynomial")
    rigid = float(fit.mass) - model.added_mass
    if not rigid > 0:
        unit = original.units["mass"]
        raise ctx.error("mass", f"the fitted total mass {fit.mass / m:.6g} {unit} is not "
                                f"above the file's added_mass ({model.added_mass / m:.6g} "
                                f"{unit}); check the units in the runs' column names")
    mass_text = _to_error(rigid / m, errors.get("mass", 0.0) / m)
    span = getattr(fit, "speed_span", None)  # the speeds the curve was fitted at
    note = (f"fitted by fuzzyship fit: RMS residual {fit.residual / s:.3g} "
            f"{original.units['speed']} over "
            f"{len(fit.runs)} run(s)"
            + ("" if span is None else f" at {span[0] / s:.3g} to {span[1] / s:.3g} "
                                       f"{original.units['speed']}")
            + (", numbers to a hundredth of their standard errors" if any(
                math.isfinite(e) and e > 0 for e in errors.values()) else ""))
    root = _compose(text)
    res_key, res_node = _mapping_get(root, "resistance")
    edits = _value_edits(res_node, law, values)
    if edits is not None and law == "power":
        edits += _stale_unit_edits(text, res_node, ell, original.units)
    if edits is not None:
        # the same law: its numbers replaced where they stand, every comment kept, and
        # the note on a line of its own above the section (replacing an earlier note)
        line_start = text.rfind("\n", 0, res_key.start_mark.index) + 1
        above = text.rfind("\n", 0, max(line_start - 1, 0)) + 1
        pad = " " * res_key.start_mark.column
        _, law_node = _mapping_get(res_node, "law")
        # an earlier note stands after the law's value, or after a flow mapping's "}"
        # (the law's line is then the mapping's, its numbers edited above)
        law_end = res_node.end_mark.index if res_node.flow_style else law_node.end_mark.index
        if "# fitted by fuzzyship" in text[law_end:_line_end(text, law_end)]:
            # an earlier fit's note after the law (a law it changed): replaced there
            edits.append((law_end, _line_end(text, law_end), f"  # {note}"))
        elif line_start and text[above:line_start].strip().startswith("# fitted by fuzzyship"):
            edits.append((above, line_start, f"{pad}# {note}\n"))
        else:
            edits.append((line_start, line_start, f"{pad}# {note}\n"))
    else:
        law_items = [("law", law)] + [
            (k, f"[{', '.join(v)}]" if isinstance(v, list) else v) for k, v in values.items()]
        # to the end of the section's last line: its comment was about the old law
        start, end = res_node.start_mark.index, _line_end(text, _last_leaf(res_node).end_mark.index)
        if res_node.flow_style:
            block = "{" + ", ".join(f"{k}: {v}" for k, v in law_items) + "}  # " + note
            end = _line_end(text, res_node.end_mark.index)
        else:
            pad = " " * res_node.value[0][0].start_mark.column
            block = "\n".join(f"{pad if i else ''}{k}: {v}" + (f"  # {note}" if i == 0 else "")
                              for i, (k, v) in enumerate(law_items))
        edits = [(start, end, block)]
    _, added_node = _mapping_get(root, "added_mass")
    if isinstance(added_node, ScalarNode) and added_node.value == "estimate":
        # the estimate needs law: holtrop's particulars, which the fitted law has not
        edits.append((added_node.start_mark.index, _line_end(text, added_node.end_mark.index),
                      f"{_format(model.added_mass / m)}  # estimated from the hull "
                      "particulars before the fit"))
    mass_key, mass_node = _mapping_get(root, "mass")
    if mass_node is not None:
        edits.append((mass_node.start_mark.index, mass_node.end_mark.index, mass_text))
    else:
        # before the resistance section and any note above it, so a refit finds the note
        line_start = text.rfind("\n", 0, res_key.start_mark.index) + 1
        line = f"mass: {mass_text}  # fitted\n"
        notes = [k for k, (_, _, new) in enumerate(edits)
                 if new.lstrip().startswith("# fitted by fuzzyship")]
        if notes and edits[notes[0]][0] == edits[notes[0]][1]:  # a new note: mass first
            start, end, new = edits[notes[0]]
            edits[notes[0]] = (start, end, line + new)
        else:  # at the note it replaces, or at the section
            first = edits[notes[0]][0] if notes else line_start
            edits.append((first, first, line))
    written_mass = float(mass_text) * m + model.added_mass

    def check(written, check_ctx):
        u = np.linspace(*written.speed_range, 101)
        # to the bit, the numbers written; and near the fit itself (the rounding moves a
        # number by a hundredth of its standard error, a slip of units by a factor)
        exact = (np.allclose(written.curve(u), written_curve(u), rtol=1e-9, atol=1e-9)
                 and math.isclose(written.total_mass, written_mass, rel_tol=1e-9))
        near = (np.allclose(written.curve(u), curve(u), rtol=1e-3, atol=1e-6)
                and math.isclose(written.total_mass, fit.mass, rel_tol=1e-3))
        if not (exact and near):
            raise check_ctx.error("resistance", "the written file does not read back to the "
                                                "fitted curve and mass; nothing was written")

    return _write_checked(output, _apply(text, edits), check)


def _stale_unit_edits(text, res_node, exponent: str, units) -> list:
    """The edit that rewrites the unit in brackets of the power law's coefficient
    comment (``coefficient: 0.5  # [kN/kn^2]``) for a fitted ``exponent`` (as written)
    other than the file's, so the comment does not keep the old exponent's unit; none
    when the exponent is the same or no bracket of the comment reads as a unit of the
    law (a slash and the file's force unit in it)."""
    _, exp_node = _mapping_get(res_node, "exponent")
    _, coef_node = _mapping_get(res_node, "coefficient")
    try:
        same = float(exp_node.value) == float(exponent)
    except (AttributeError, TypeError, ValueError):
        same = False
    if same or not isinstance(coef_node, ScalarNode):
        return []
    start = coef_node.end_mark.index
    end = _line_end(text, start)
    hash_at = text.find("#", start, end)
    if hash_at < 0:
        return []
    # a unit of this law: a bracket with a slash and the file's force unit in it
    # ("[kN/kn^2]", "[N s^2/m^2]"), not a citation, a note or another quantity's unit
    force = re.compile(rf"(?<![A-Za-z]){re.escape(units['force'])}(?![A-Za-z])")
    found = next((m for m in re.finditer(r"\[([^\]\n]*)\]", text[hash_at:end])
                  if "/" in m.group(1) and force.search(m.group(1))), None)
    if found is None:
        return []
    speed = units["speed"]
    speed = f"({speed})" if "/" in speed else speed
    unit = f"[{units['force']}/{speed}^{exponent}]"
    return [(hash_at + found.start(), hash_at + found.end(), unit)]


def _line_end(text: str, index: int) -> int:
    """Where the line holding ``index`` ends (before its newline): a value's trailing
    comment goes with it."""
    end = text.find("\n", index)
    return len(text) if end < 0 else end


def _to_error(value: float, error) -> str:
    """``value`` written to a hundredth of its standard error ``error`` (all digits when
    that is not a finite positive number): what the data know, and no more."""
    if error is None or not (math.isfinite(error) and error > 0) or value == 0.0:
        return _format(value)
    decimals = -math.floor(math.log10(error / 100.0))
    rounded = round(float(value), decimals)
    if rounded == 0.0:  # far below its error, but not 0: two digits say as much
        return _format(float(f"{float(value):.2g}"))
    return _format(rounded)


def _value_edits(res_node, law, values):
    """Edits replacing the numbers of ``resistance:`` in place when the file already
    writes this law with these keys (and as many coefficients), else None."""
    _, law_node = _mapping_get(res_node, "law")
    if not isinstance(law_node, ScalarNode) or law_node.value != law:
        return None
    edits = []
    for key, new in values.items():
        _, node = _mapping_get(res_node, key)
        if isinstance(new, list):
            if not isinstance(node, SequenceNode) or len(node.value) != len(new):
                return None
            edits += [(item.start_mark.index, item.end_mark.index, text)
                      for item, text in zip(node.value, new, strict=True)]
        elif isinstance(node, ScalarNode):
            edits.append((node.start_mark.index, node.end_mark.index, new))
        else:
            return None
    return edits
