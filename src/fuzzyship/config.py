"""YAML configs: read, validate and write :class:`~fuzzyship.model.SurgeModel` files.

This is the only module that sees a file or a dict from one (the pattern of pvlib's
``iotools``): it maps file keys to API names and reports every problem as a
:class:`~fuzzyship.errors.ConfigError` naming the file, the key path, the value and
what is allowed. Unknown keys are refused, since an unknown key is usually a typo.

Schema (units in brackets are the defaults; see ``units`` to change them)::

    name: Container ship (Son & Nomoto)   # optional label
    source: Fossen MSS container.m        # optional citation
    units:                                # optional; SI if absent
      speed: m/s                          # or knots
      mass: kg                            # or tonnes
      force: N                            # or kN
    mass: 21753716.0                      # [kg] rigid-body mass
    added_mass: 653697.0                  # [kg] surge added mass (optional, default 0)
    resistance:
      law: power                          # R = coefficient*|u|**(exponent-1)*u
      coefficient: 6632.8                 # [N s^l/m^l] in SI; in force/speed**l units
      exponent: 2.0
      # or: law: table, speed: [...], force: [...]
      # or: law: polynomial, coefficients: [c1, c2, ...]  R = sum c_k |u|**(k-1) u
    speed_range: [0.0, 17.0]              # [m/s]
    tolerance: 0.05                       # [m/s] largest speed band of a rule
    regimes:
      - name: manoeuvring
        membership: {shape: trapmf, params: [0.0, 0.0, 5.0, 8.0]}
        nodes: [...]                      # optional rule nodes [m/s]
        tune: {free: [2, 3], bounds: [[4, 6], [7, 9]]}   # optional, for fuzzyship tune
      - name: sea
        membership: {shape: trapmf, params: [5.0, 8.0, 17.0, 17.0]}
    propeller:                            # optional
      diameter: 6.533                     # [m]
      kt: [0.527, -0.455]                 # K_T(J) coefficients, increasing powers
      wake_fraction: 0.184
      thrust_deduction: 0.175
      water_density: 1025.0               # [kg/m^3]
      max_rpm: 160.0                      # [rev/min]
    manoeuvres: [...]                     # optional, for fuzzyship simulate
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from .curves import PolynomialResistance, PowerLaw, TabulatedResistance
from .errors import ConfigError, FuzzyshipError
from .manoeuvres import Manoeuvre
from .membership import SHAPES, Membership
from .model import Regime, SurgeModel

__all__ = [
    "load_model",
    "save_model",
    "load_config",
    "model_from_dict",
    "model_to_dict",
    "Manoeuvre",
    "TuneSpec",
    "KNOT",
    "UNITS",
]

#: One international knot [m/s].
KNOT = 1852.0 / 3600.0

#: Accepted units and their factor to SI, by quantity.
UNITS = {
    "speed": {"m/s": 1.0, "knots": KNOT, "kn": KNOT},
    "mass": {"kg": 1.0, "tonnes": 1000.0, "t": 1000.0},
    "force": {"N": 1.0, "kN": 1000.0},
}

# What each membership parameter measures, so that knots convert correctly.
_PARAM_KIND = {
    "trimf": ("speed",) * 3,
    "trapmf": ("speed",) * 4,
    "pimf": ("speed",) * 4,
    "smf": ("speed",) * 2,
    "zmf": ("speed",) * 2,
    "gaussmf": ("speed", "speed"),
    "gauss2mf": ("speed",) * 4,
    "gbellmf": ("speed", "none", "speed"),
    "sigmf": ("speed", "inverse"),
    "dsigmf": ("speed", "inverse", "speed", "inverse"),
    "psigmf": ("speed", "inverse", "speed", "inverse"),
}

_TOP_KEYS = {
    "name", "source", "units", "mass", "added_mass", "resistance", "speed_range",
    "tolerance", "regimes", "propeller", "manoeuvres",
}
_REQUIRED = ("mass", "resistance", "speed_range", "tolerance", "regimes")


@dataclass(frozen=True)
class TuneSpec:
    """Which membership parameters of a regime the tuner may move, and their bounds."""

    regime: str
    free: tuple[int, ...]
    bounds: tuple[tuple[float, float], ...] | None


class _Context:
    """Carries the file name so every error can name it."""

    def __init__(self, file):
        self.file = None if file is None else str(file)

    def error(self, key, message):
        return ConfigError(message, file=self.file, key=key)


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate keys (PyYAML silently keeps the last)."""


def _construct_mapping(loader, node, deep=False):
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", key_node.start_mark
            )
        seen.add(key)
    return yaml.SafeLoader.construct_mapping(loader, node, deep)


_UniqueKeyLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping
)


# -- small validators -------------------------------------------------------------


def _check_keys(ctx, key, mapping, allowed, required=()):
    if not isinstance(mapping, dict):
        raise ctx.error(key or "<top>", f"must be a mapping, got {mapping!r}")
    for k in mapping:
        if k not in allowed:
            close = difflib.get_close_matches(str(k), sorted(allowed), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            path = f"{key}.{k}" if key else str(k)
            raise ctx.error(path, f"unknown key{hint} Allowed keys: {sorted(allowed)}")
    for k in required:
        if k not in mapping:
            path = f"{key}.{k}" if key else k
            raise ctx.error(path, "is required but missing")


def _number(ctx, key, value, *, positive=False, nonneg=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ctx.error(key, f"must be a number, got {value!r} ({type(value).__name__})")
    v = float(value)
    if not math.isfinite(v):
        raise ctx.error(key, f"must be finite, got {value!r}")
    if positive and not v > 0:
        raise ctx.error(key, f"must be > 0, got {value!r}")
    if nonneg and not v >= 0:
        raise ctx.error(key, f"must be >= 0, got {value!r}")
    return v


def _numbers(ctx, key, value, *, length=None, min_length=None):
    if not isinstance(value, (list, tuple)):
        raise ctx.error(key, f"must be a list of numbers, got {value!r}")
    if length is not None and len(value) != length:
        raise ctx.error(key, f"must hold exactly {length} numbers, got {len(value)}: {value!r}")
    if min_length is not None and len(value) < min_length:
        raise ctx.error(key, f"must hold at least {min_length} numbers, got {len(value)}")
    return [_number(ctx, f"{key}[{i}]", v) for i, v in enumerate(value)]


def _string(ctx, key, value):
    if not isinstance(value, str) or not value.strip():
        raise ctx.error(key, f"must be a non-empty string, got {value!r}")
    return value


# -- reading ------------------------------------------------------------------------


def load_config(path) -> dict:
    """Read a YAML file into a plain dict (no validation), with clear parse errors."""
    ctx = _Context(path)
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError("file not found", file=str(path)) from None
    except OSError as exc:
        raise ConfigError(f"cannot read: {exc.strerror}", file=str(path)) from None
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ctx.error(None, f"is not valid YAML{where}: {problem}") from None
    if not isinstance(data, dict):
        raise ctx.error(None, f"must hold a mapping of keys at the top, got {type(data).__name__}")
    return data


def _units(ctx, data):
    raw = data.get("units", {}) or {}
    _check_keys(ctx, "units", raw, set(UNITS))
    factors = {}
    for quantity, table in UNITS.items():
        unit = raw.get(quantity, next(iter(table)))
        if unit not in table:
            raise ctx.error(
                f"units.{quantity}", f"unknown unit {unit!r}; allowed: {sorted(table)}"
            )
        factors[quantity] = table[unit]
    return factors


def _resistance(ctx, raw, units):
    key = "resistance"
    if not isinstance(raw, dict):
        raise ctx.error(key, f"must be a mapping with a 'law' key, got {raw!r}")
    law = raw.get("law")
    speed, force = units["speed"], units["force"]
    try:
        if law == "power":
            _check_keys(ctx, key, raw, {"law", "coefficient", "exponent"},
                        ("coefficient", "exponent"))
            exponent = _number(ctx, f"{key}.exponent", raw["exponent"], positive=True)
            coefficient = _number(ctx, f"{key}.coefficient", raw["coefficient"], positive=True)
            # R[force unit] = c' u[speed unit]**l  ->  SI coefficient
            return PowerLaw(coefficient * force / speed**exponent, exponent)
        if law == "table":
            _check_keys(ctx, key, raw, {"law", "speed", "force"}, ("speed", "force"))
            u = _numbers(ctx, f"{key}.speed", raw["speed"], min_length=3)
            r = _numbers(ctx, f"{key}.force", raw["force"], min_length=3)
            if len(u) != len(r):
                raise ctx.error(
                    key, f"speed and force must have equal lengths, got {len(u)} and {len(r)}"
                )
            return TabulatedResistance(np.array(u) * speed, np.array(r) * force)
        if law == "polynomial":
            _check_keys(ctx, key, raw, {"law", "coefficients"}, ("coefficients",))
            c = _numbers(ctx, f"{key}.coefficients", raw["coefficients"], min_length=1)
            # c_k [force unit / speed unit**k] -> SI
            return PolynomialResistance(
                tuple(ck * force / speed**k for k, ck in enumerate(c, 1))
            )
    except ConfigError:
        raise
    except FuzzyshipError as exc:
        raise ctx.error(key, str(exc)) from None
    raise ctx.error(f"{key}.law", f"must be 'power', 'polynomial' or 'table', got {law!r}")


def _membership(ctx, key, raw, speed_factor):
    _check_keys(ctx, key, raw, {"shape", "params"}, ("shape", "params"))
    shape = raw["shape"]
    if shape not in SHAPES:
        close = difflib.get_close_matches(str(shape), sorted(SHAPES), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ctx.error(f"{key}.shape", f"unknown shape {shape!r}{hint}; allowed: {sorted(SHAPES)}")
    params = _numbers(ctx, f"{key}.params", raw["params"])
    kinds = _PARAM_KIND.get(shape, ())
    if len(params) == len(kinds):
        params = [
            p * speed_factor if k == "speed" else p / speed_factor if k == "inverse" else p
            for p, k in zip(params, kinds)
        ]
    try:
        return Membership(shape, tuple(params))
    except FuzzyshipError as exc:
        raise ctx.error(f"{key}.params", str(exc)) from None


def _tune_spec(ctx, key, raw, name, n_params):
    _check_keys(ctx, key, raw, {"free", "bounds"}, ("free",))
    free = raw["free"]
    if not isinstance(free, list) or not free:
        raise ctx.error(f"{key}.free", f"must be a non-empty list of parameter indices, got {free!r}")
    out = []
    for i, f in enumerate(free):
        if isinstance(f, bool) or not isinstance(f, int) or not 0 <= f < n_params:
            raise ctx.error(
                f"{key}.free[{i}]", f"must be an index 0..{n_params - 1} of params, got {f!r}"
            )
        out.append(f)
    if len(set(out)) != len(out):
        raise ctx.error(f"{key}.free", f"lists an index twice: {free!r}")
    bounds = raw.get("bounds")
    if bounds is not None:
        if not isinstance(bounds, list) or len(bounds) != len(out):
            raise ctx.error(
                f"{key}.bounds", f"must hold one [low, high] pair per free index, got {bounds!r}"
            )
        pairs = []
        for i, pair in enumerate(bounds):
            lo, hi = _numbers(ctx, f"{key}.bounds[{i}]", pair, length=2)
            if not lo < hi:
                raise ctx.error(f"{key}.bounds[{i}]", f"must have low < high, got {pair!r}")
            pairs.append((lo, hi))
        bounds = tuple(pairs)
    return TuneSpec(name, tuple(out), bounds)


def _regimes(ctx, raw, units):
    key = "regimes"
    if not isinstance(raw, list) or not raw:
        raise ctx.error(key, f"must be a non-empty list of regimes, got {raw!r}")
    regimes, specs = [], []
    for i, item in enumerate(raw):
        k = f"{key}[{i}]"
        _check_keys(ctx, k, item, {"name", "membership", "nodes", "tune"}, ("name", "membership"))
        name = _string(ctx, f"{k}.name", item["name"])
        mf = _membership(ctx, f"{k}.membership", item["membership"], units["speed"])
        nodes = None
        if item.get("nodes") is not None:
            nodes = tuple(x * units["speed"] for x in _numbers(ctx, f"{k}.nodes", item["nodes"],
                                                               min_length=2))
        try:
            regimes.append(Regime(name, mf, nodes))
        except FuzzyshipError as exc:
            raise ctx.error(k, str(exc)) from None
        if item.get("tune") is not None:
            specs.append(_tune_spec(ctx, f"{k}.tune", item["tune"], name, len(mf.params)))
    return regimes, specs


def _propeller(ctx, raw):
    from .propulsion import Propeller

    key = "propeller"
    allowed = {"diameter", "kt", "wake_fraction", "thrust_deduction", "water_density", "max_rpm"}
    _check_keys(ctx, key, raw, allowed, ("diameter", "kt"))
    kwargs = {
        "diameter": _number(ctx, f"{key}.diameter", raw["diameter"], positive=True),
        "kt": tuple(_numbers(ctx, f"{key}.kt", raw["kt"], min_length=1)),
    }
    for name in ("wake_fraction", "thrust_deduction"):
        if name in raw:
            kwargs[name] = _number(ctx, f"{key}.{name}", raw[name])
    if "water_density" in raw:
        kwargs["water_density"] = _number(ctx, f"{key}.water_density", raw["water_density"],
                                          positive=True)
    if "max_rpm" in raw:
        kwargs["max_shaft_speed"] = (
            _number(ctx, f"{key}.max_rpm", raw["max_rpm"], positive=True) / 60.0
        )
    try:
        return Propeller(**kwargs)
    except FuzzyshipError as exc:
        raise ctx.error(key, str(exc)) from None


def _manoeuvres(ctx, raw, units, has_propeller):
    key = "manoeuvres"
    if not isinstance(raw, list) or not raw:
        raise ctx.error(key, f"must be a non-empty list, got {raw!r}")
    out = []
    for i, item in enumerate(raw):
        k = f"{key}[{i}]"
        _check_keys(ctx, k, item, {"name", "thrust", "rpm", "times", "u0", "duration"},
                    ("name", "times", "u0"))
        name = _string(ctx, f"{k}.name", item["name"])
        if ("thrust" in item) == ("rpm" in item):
            raise ctx.error(k, "needs exactly one of 'thrust' [force unit] and 'rpm' [rev/min]")
        kind = "thrust" if "thrust" in item else "rpm"
        if kind == "rpm" and not has_propeller:
            raise ctx.error(f"{k}.rpm", "needs a 'propeller' section")
        times = _numbers(ctx, f"{k}.times", item["times"], min_length=1)
        values = _numbers(ctx, f"{k}.{kind}", item[kind], length=len(times))
        if any(b <= a for a, b in zip(times, times[1:])) or times[0] < 0:
            raise ctx.error(f"{k}.times", f"must start >= 0 and increase strictly, got {times!r}")
        factor = units["force"] if kind == "thrust" else 1.0
        duration = _number(ctx, f"{k}.duration", item.get("duration", max(times[-1], 1.0)),
                           positive=True)
        u0 = _number(ctx, f"{k}.u0", item["u0"]) * units["speed"]
        out.append(Manoeuvre(name, kind, tuple(times), tuple(v * factor for v in values),
                             u0, duration))
    return tuple(out)


@dataclass(frozen=True)
class _Loaded:
    model: SurgeModel
    tune: tuple[TuneSpec, ...]
    manoeuvres: tuple[Manoeuvre, ...]
    source: str | None


def model_from_dict(data: dict, *, file=None) -> _Loaded:
    """Validate a config mapping and build the model (``file`` only names errors)."""
    ctx = _Context(file)
    _check_keys(ctx, None, data, _TOP_KEYS, _REQUIRED)
    units = _units(ctx, data)
    name = _string(ctx, "name", data["name"]) if "name" in data else "ship"
    source = _string(ctx, "source", data["source"]) if "source" in data else None
    mass = _number(ctx, "mass", data["mass"], positive=True) * units["mass"]
    added = _number(ctx, "added_mass", data.get("added_mass", 0.0), nonneg=True) * units["mass"]
    curve = _resistance(ctx, data["resistance"], units)
    lo, hi = _numbers(ctx, "speed_range", data["speed_range"], length=2)
    if not lo < hi:
        raise ctx.error("speed_range", f"must have low < high, got {data['speed_range']!r}")
    tol = _number(ctx, "tolerance", data["tolerance"], positive=True) * units["speed"]
    regimes, specs = _regimes(ctx, data["regimes"], units)
    propeller = _propeller(ctx, data["propeller"]) if data.get("propeller") is not None else None
    try:
        model = SurgeModel(
            mass=mass,
            added_mass=added,
            curve=curve,
            speed_range=(lo * units["speed"], hi * units["speed"]),
            tolerance=tol,
            regimes=regimes,
            name=name,
            propeller=propeller,
        )
    except FuzzyshipError as exc:
        msg = str(exc)
        key = "regimes"
        if "speed_range" in msg and "regime" not in msg:
            key = "speed_range"
        for i, r in enumerate(regimes):
            if f"regime {r.name!r}" in msg:
                key = f"regimes[{i}]"
        raise ctx.error(key, msg) from None
    manoeuvres = (
        _manoeuvres(ctx, data["manoeuvres"], units, propeller is not None)
        if data.get("manoeuvres") is not None
        else ()
    )
    for m in manoeuvres:
        if not model.speed_range[0] <= m.u0 <= model.speed_range[1]:
            raise ctx.error(
                "manoeuvres", f"{m.name!r}: u0 = {m.u0!r} m/s is outside speed_range"
            )
    return _Loaded(model, tuple(specs), manoeuvres, source)


def load_model(path) -> SurgeModel:
    """Load and validate a YAML config into a :class:`~fuzzyship.model.SurgeModel`.

    Raises
    ------
    ConfigError
        Naming the file, the key path, the value and what is allowed.
    """
    return model_from_dict(load_config(path), file=path).model


# -- writing --------------------------------------------------------------------------


def model_to_dict(model: SurgeModel, *, source: str | None = None) -> dict:
    """The config mapping of ``model``, in SI units (floats written exactly)."""
    curve = model.curve
    if isinstance(curve, PowerLaw):
        resistance = {"law": "power", "coefficient": curve.coefficient, "exponent": curve.exponent}
    elif isinstance(curve, PolynomialResistance):
        resistance = {"law": "polynomial", "coefficients": list(curve.coefficients)}
    elif isinstance(curve, TabulatedResistance):
        resistance = {"law": "table", "speed": curve.speed.tolist(), "force": curve.force.tolist()}
    else:
        raise ConfigError(
            f"a {type(curve).__name__} cannot be written to YAML; use a power law or a table"
        )
    data = {"name": model.name}
    if source:
        data["source"] = source
    data.update(
        {
            "mass": model.mass,
            "added_mass": model.added_mass,
            "resistance": resistance,
            "speed_range": list(model.speed_range),
            "tolerance": model.tolerance,
            "regimes": [],
        }
    )
    for r in model.regimes:
        item = {"name": r.name, "membership": r.membership.to_dict()}
        if r.nodes is not None:
            item["nodes"] = list(r.nodes)
        data["regimes"].append(item)
    p = model.propeller
    if p is not None:
        data["propeller"] = {
            "diameter": p.diameter,
            "kt": list(p.kt),
            "wake_fraction": p.wake_fraction,
            "thrust_deduction": p.thrust_deduction,
            "water_density": p.water_density,
        }
        if p.max_shaft_speed is not None:
            data["propeller"]["max_rpm"] = p.max_shaft_speed * 60.0
    return data


def save_model(model: SurgeModel, path) -> Path:
    """Write ``model`` as a YAML config in SI units; :func:`load_model` reads it back."""
    path = Path(path)
    text = yaml.safe_dump(model_to_dict(model), sort_keys=False, default_flow_style=None)
    path.write_text(
        "# fuzzyship surge model, SI units: speeds [m/s], mass [kg], force [N]\n" + text,
        encoding="utf-8",
    )
    return path


# -- tuned files: the user's text with only the tuned numbers replaced ------------------


def _format_list(values) -> str:
    return "[" + ", ".join(repr(float(v)) for v in values) + "]"


def _mapping_get(node, key):
    for k, v in node.value:
        if k.value == key:
            return k, v
    return None, None


def write_tuned(source, output, tuned: SurgeModel) -> Path:
    """Write ``tuned`` as an edit of the YAML file ``source``: comments, key order and
    units stay; only membership ``params`` (and rule ``nodes``, when the tuned model
    has them) are replaced, converted back to the file's units."""
    ctx = _Context(source)
    text = Path(source).read_text(encoding="utf-8")
    data = load_config(source)
    units = _units(ctx, data)
    root = yaml.compose(text, Loader=_UniqueKeyLoader)
    _, regimes_node = _mapping_get(root, "regimes")
    if regimes_node is None or len(regimes_node.value) != len(tuned.regimes):
        raise ctx.error("regimes", "does not match the tuned model's regimes")
    edits = []  # (start, end, replacement)
    for i, (node, regime) in enumerate(zip(regimes_node.value, tuned.regimes)):
        _, name_node = _mapping_get(node, "name")
        if name_node is None or name_node.value != regime.name:
            raise ctx.error(f"regimes[{i}].name", f"expected {regime.name!r}")
        _, mf_node = _mapping_get(node, "membership")
        _, params_node = _mapping_get(mf_node, "params")
        kinds = _PARAM_KIND.get(regime.membership.shape, ())
        s = units["speed"]
        values = [
            p / s if k == "speed" else p * s if k == "inverse" else p
            for p, k in zip(regime.membership.params, kinds)
        ]
        edits.append((params_node.start_mark.index, params_node.end_mark.index,
                      _format_list(values)))
        if regime.nodes is not None:
            nodes_text = _format_list(x / s for x in regime.nodes)
            key_node, nodes_node = _mapping_get(node, "nodes")
            if nodes_node is not None:
                edits.append((nodes_node.start_mark.index, nodes_node.end_mark.index, nodes_text))
            else:
                # a new key, after the membership, at the regime's own indentation
                mf_key, _ = _mapping_get(node, "membership")
                line_end = text.find("\n", mf_node.end_mark.index)
                line_end = len(text) if line_end < 0 else line_end
                indent = " " * mf_key.start_mark.column
                edits.append((line_end, line_end, f"\n{indent}nodes: {nodes_text}"))
    for start, end, new in sorted(edits, reverse=True):
        text = text[:start] + new + text[end:]
    output = Path(output)
    output.write_text(text, encoding="utf-8")
    # the written file must load back to the tuned model
    model_from_dict(load_config(output), file=output)
    return output
