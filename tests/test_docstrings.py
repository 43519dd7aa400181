"""Every public callable documents its parameters, and every numeric one its unit.

The project rule is "SI in the Python API; every parameter documents its unit in
brackets" (``u : float or array_like`` / ``    Speed [m/s].``; dimensionless ``[-]``).
This module checks it on the public API. ruff's pydocstyle rules (``D``, numpy
convention, ``pyproject.toml``) check that the docstrings exist and are well formed;
this test checks what they say.

Scope
-----
* Every name in ``fuzzyship.__all__``. A module listed there (``linearize``,
  ``partition``, ``paper``, ``tune``) stands for the names in its own ``__all__``.
* The ``__all__`` of the public adapter and layer modules ``fuzzyship.control``,
  ``fuzzyship.mpc``, ``fuzzyship.envs`` (skipped if gymnasium is missing; likewise
  ``control`` without python-control),
  ``fuzzyship.plot`` and ``fuzzyship.blend``. Of ``blend`` only the Python layer
  (``BlendTable``, ``RegimeCells``, ``evaluate``): ``blend_eval`` and ``blend_value``
  are compiled kernels over packed arrays, documented by the layout comment at the top
  of ``blend.py``, and are excluded (:data:`KERNELS`).
* ``fuzzyship.engine`` is not public API: its entry points are numba kernels over
  packed tables and status codes, reached through ``simulate`` and ``SurgeModel`` (its
  own docstring says the Python layer is :mod:`fuzzyship.simulate`), and documented
  for maintainers in ``docs/engine.md``. It is out of scope.
* Constants and other non-callables are skipped. For a class: its constructor and
  every public method, classmethod and staticmethod defined in fuzzyship (in the class
  or a fuzzyship base; inherited ones are checked once, where they are defined).
  Properties take no parameters and are skipped; methods inherited from numpy,
  gymnasium, builtins etc. are skipped.

Rules
-----
For each callable, every parameter of its signature except ``self``, ``cls``,
``*args``, ``**kwargs`` and private ones (``_name``) must be

1. documented in a numpydoc ``Parameters`` (or ``Other Parameters``) section of its
   docstring, as ``name : type`` with the description indented below; names may be
   combined (``u_a, u_b : float``). A class's constructor parameters may instead be in
   its ``Attributes`` section (or in an ``__init__`` docstring). Or,
2. for a short docstring (one paragraph, no ``Parameters`` section) of a callable with
   one or two parameters, named inline as ````name```` followed, within the clause, by
   its unit in brackets: ``Secant line [N] at speeds ``u`` [m/s].`` A parameter
   annotated with a non-numeric type (``name: str``, or ``steps: int``, a count)
   needs no unit inline; any other parameter that is not a number (``ax``, ``path``
   ...) goes in a ``Parameters`` section, where its type says so.

In a ``Parameters``/``Attributes`` entry, a *numeric* parameter, one whose type
mentions ``float``, ``array_like`` or ``ndarray``, carries a unit in brackets in its
description (``[m/s]``, ``[N]``, ``[N s/m]``, ``[-]`` for a dimensionless number).
Integers are counts or indices and are exempt (``int``, ``tuple of int``,
``array_like of int``, ``ndarray of bool``); so are types with no number in them
(``str``, ``callable``, ``ResistanceCurve`` ...). A citation such as ``[1]`` or
``[HM82]`` or an interval such as ``[u_a, u_b]`` is not a unit.

The test runs once per source file of the package, so the report names the file to
fix, and the failure lists every offender there with the fix it needs.
"""

from __future__ import annotations

import importlib
import inspect
import re
from collections import defaultdict
from pathlib import Path

import pytest

import fuzzyship

#: Modules whose ``__all__`` is public API besides ``fuzzyship.__all__``: name -> the
#: package an import of it needs (None: always importable).
PUBLIC_MODULES = {
    "fuzzyship.control": "control",
    "fuzzyship.mpc": None,
    "fuzzyship.envs": "gymnasium",
    "fuzzyship.plot": None,
    "fuzzyship.blend": None,
}

#: Compiled kernels over packed arrays: public to compiled code, not to users.
KERNELS = {"fuzzyship.blend.blend_eval", "fuzzyship.blend.blend_value"}

SKIPPED_PARAMETERS = {"self", "cls"}

_HEADER = re.compile(r"^(?P<title>[A-Z][A-Za-z ]+)\n-{3,}[ \t]*$", re.M)
_PARAMETER_SECTIONS = ("Parameters", "Other Parameters")
_CLASS_SECTIONS = ("Parameters", "Other Parameters", "Attributes")

# a unit in brackets: not glued to a name (``x[i]``, ``dict[str, float]``), not a
# citation (``[1]``, ``[HM82]``), not an interval or a list (no comma inside)
UNIT = r"(?<![\w\]\)])\[(?![0-9]+\])(?![A-Z]{2,}[0-9]*\])[^\[\],\n]{1,30}\]"
_UNIT = re.compile(UNIT)
_NUMERIC_TYPE = re.compile(r"\bfloat\b|array_like|array-like|\bndarray\b")
# integer and boolean containers: counts, indices and masks, exempt
_INTEGER_CONTAINER = re.compile(
    r"\b(array_like|array-like|ndarray|sequence|list|tuple|array)s?\s+of\s+(int|bool)\w*"
)
# an annotation naming none of these is not a number (``int`` is a count, exempt)
_NUMERIC_ANNOTATION = re.compile(r"float|complex|ArrayLike|ndarray|NDArray|Real|Number")

_SRC = Path(fuzzyship.__file__).resolve().parent


# --- collecting the public callables -------------------------------------------------


def _exports(module):
    """The objects of ``module.__all__``, as (public name, object)."""
    for name in getattr(module, "__all__", ()):
        yield f"{module.__name__}.{name}", getattr(module, name)


def _public_objects():
    """(public name, object) of every callable in scope, and the skipped modules."""
    found, skipped = [], {}
    for name in fuzzyship.__all__:
        obj = getattr(fuzzyship, name)
        if inspect.ismodule(obj):
            found.extend(_exports(obj))
        else:
            found.append((f"fuzzyship.{name}", obj))
    for module_name, needs in PUBLIC_MODULES.items():
        if needs is not None:
            try:
                importlib.import_module(needs)
            except ImportError:
                skipped[module_name] = f"{needs} is not installed"
                continue
        found.extend(_exports(importlib.import_module(module_name)))
    return found, skipped


def _defined_in_fuzzyship(obj) -> bool:
    return (getattr(obj, "__module__", None) or "").split(".")[0] == "fuzzyship"


def _methods(cls):
    """(name, function) of the public methods ``cls`` has from fuzzyship classes."""
    seen = set()
    for klass in cls.__mro__:
        if not _defined_in_fuzzyship(klass):
            continue
        for name, raw in vars(klass).items():
            if name.startswith("_") or name in seen:
                continue
            seen.add(name)
            if isinstance(raw, (classmethod, staticmethod)):
                raw = raw.__func__
            if inspect.isfunction(raw):
                yield name, raw


def _callables():
    """Every callable to check, once each: {qualified name: (object, kind)}."""
    found, skipped = _public_objects()
    todo = {}
    for public, obj in found:
        if inspect.isclass(obj):
            if not _defined_in_fuzzyship(obj):
                continue
            todo.setdefault(f"{obj.__module__}.{obj.__qualname__}", (obj, "class"))
            for _, function in _methods(obj):
                key = f"{function.__module__}.{function.__qualname__}"
                todo.setdefault(key, (function, "method"))
        elif inspect.isfunction(obj) and _defined_in_fuzzyship(obj):
            key = f"{obj.__module__}.{obj.__qualname__}"
            if key not in KERNELS and public not in KERNELS:
                todo.setdefault(key, (obj, "function"))
        # constants, numba dispatchers (kernels) and modules are not checked
    return todo, skipped


# --- reading numpydoc ----------------------------------------------------------------


def _sections(doc: str) -> dict[str, str]:
    """Section title -> body of a numpydoc docstring (``inspect.getdoc`` text)."""
    heads = list(_HEADER.finditer(doc))
    return {
        h.group("title").strip(): doc[h.end(): heads[i + 1].start() if i + 1 < len(heads)
                                      else len(doc)]
        for i, h in enumerate(heads)
    }


def _entries(body: str) -> dict[str, tuple[str | None, str]]:
    """Parameter name -> (type or None, description) of a Parameters-like section."""
    entries: dict[str, tuple[str | None, list[str]]] = {}
    indent = None
    current: list[str] | None = None
    for line in body.split("\n"):
        if not line.strip():
            continue
        depth = len(line) - len(line.lstrip())
        if indent is None:
            indent = depth
        if depth <= indent:
            names, colon, kind = line.strip().partition(" : ")
            if not colon and line.rstrip().endswith(" :"):
                names, kind = line.strip()[:-2], ""
            current = []
            for name in names.split(","):
                name = name.strip().lstrip("*")
                if name:
                    entries[name] = (kind.strip() or None, current)
        elif current is not None:
            current.append(line.strip())
    return {name: (kind, " ".join(text)) for name, (kind, text) in entries.items()}


def _is_numeric(kind: str) -> bool:
    return bool(_NUMERIC_TYPE.search(_INTEGER_CONTAINER.sub("", kind)))


def _annotated_non_numeric(parameter: inspect.Parameter) -> bool:
    annotation = parameter.annotation
    if annotation is inspect.Parameter.empty:
        return False
    text = annotation if isinstance(annotation, str) else getattr(
        annotation, "__name__", repr(annotation))
    return not _NUMERIC_ANNOTATION.search(text)


def _named_inline(doc: str, name: str) -> tuple[bool, bool]:
    """Whether ``name`` is named as ````name```` in ``doc``, and with a unit after it."""
    mentions = [m.end() for m in re.finditer(rf"``{re.escape(name)}``", doc)]
    with_unit = any(re.match(rf"[^`.;:]{{0,40}}?{UNIT}", doc[end:]) for end in mentions)
    return bool(mentions), with_unit


# --- the check -----------------------------------------------------------------------


def _where(obj) -> str:
    target = inspect.unwrap(obj)
    try:
        path = Path(inspect.getsourcefile(target)).resolve()
        line = inspect.getsourcelines(target)[1]
    except (TypeError, OSError):
        return "?"
    try:
        shown = path.relative_to(_SRC.parent.parent)  # src/fuzzyship/... in a checkout
    except ValueError:
        shown = path
    return f"{shown}:{line}"


def _line(obj) -> int:
    try:
        return inspect.getsourcelines(inspect.unwrap(obj))[1]
    except (TypeError, OSError):
        return 0


def _source_file(obj) -> str:
    try:
        return Path(inspect.getsourcefile(inspect.unwrap(obj))).name
    except TypeError:
        return "?"


def _parameters(obj) -> list[inspect.Parameter]:
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    return [
        p for p in signature.parameters.values()
        if p.name not in SKIPPED_PARAMETERS and not p.name.startswith("_")
        and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
    ]


def _doc(obj, kind: str) -> str:
    if kind != "class":
        return inspect.getdoc(obj) or ""
    doc = inspect.cleandoc(obj.__dict__.get("__doc__") or "")
    init = obj.__dict__.get("__init__")
    if init is not None and inspect.isfunction(init) and init.__doc__:
        doc += "\n\n" + inspect.cleandoc(init.__doc__)
    return doc


def problems(qualname: str, obj, kind: str) -> list[str]:
    """What ``obj``'s docstring lacks, one line per parameter, each with its fix."""
    parameters = _parameters(obj)
    if not parameters:
        return []
    doc = _doc(obj, kind)
    where = f"{qualname} ({_where(obj)})"
    titles = _CLASS_SECTIONS if kind == "class" else _PARAMETER_SECTIONS
    sections = _sections(doc)
    entries: dict[str, tuple[str | None, str]] = {}
    for title in titles:
        if title in sections:
            entries.update(_entries(sections[title]))
    section = " or ".join(f"'{t}'" for t in titles[::2])
    names = [p.name for p in parameters]

    if not entries:
        short = "\n\n" not in doc.strip() and len(parameters) <= 2
        if short:
            out = []
            for p in parameters:
                named, with_unit = _named_inline(doc, p.name)
                if with_unit or (named and _annotated_non_numeric(p)):
                    continue
                how = (f"put its unit in brackets right after ``{p.name}``" if named
                       else f"name it inline as ``{p.name}`` with its unit in brackets")
                out.append(f"{where}: parameter `{p.name}` is not documented: {how}, "
                           f"or (for a parameter that is not a number) add a numpydoc "
                           f"{section} section")
            return out
        listed = ", ".join(f"`{n}`" for n in names)
        plural = len(names) > 1
        return [f"{where}: parameter{'s' if plural else ''} {listed} "
                f"{'are' if plural else 'is'} not documented: add a numpydoc {section} "
                f"section (`{names[0]} : <type>` / `    <description> [unit].`)"]

    out = []
    for p in parameters:
        if p.name not in entries:
            out.append(f"{where}: parameter `{p.name}` is missing from the {section} "
                       f"section: add `{p.name} : <type>` with a description (and a "
                       "unit in brackets if it is a number)")
            continue
        kind_text, description = entries[p.name]
        if kind_text is None:
            out.append(f"{where}: parameter `{p.name}` has no type: write "
                       f"`{p.name} : <type>`")
        elif _is_numeric(kind_text) and not _UNIT.search(description):
            out.append(f"{where}: parameter `{p.name}` ({kind_text}) has no unit in "
                       "brackets in its description: add e.g. [m/s], [N], [s], "
                       "or [-] if it is dimensionless")
    return out


_TODO, _SKIPPED = _callables()
_BY_FILE: dict[str, list[tuple[str, object, str]]] = defaultdict(list)
for _name, (_obj, _kind) in _TODO.items():
    _BY_FILE[_source_file(_obj)].append((_name, _obj, _kind))
for _items in _BY_FILE.values():  # report in source order
    _items.sort(key=lambda item: (_line(item[1]), item[0]))

_CASES = [pytest.param(f, id=f) for f in sorted(_BY_FILE)] + [
    pytest.param(m, id=m, marks=pytest.mark.skip(reason=r)) for m, r in _SKIPPED.items()
]


@pytest.mark.parametrize("source_file", _CASES)
def test_parameters_documented_with_units(source_file):
    offenders = [line for name, obj, kind in _BY_FILE[source_file]
                 for line in problems(name, obj, kind)]
    if offenders:
        pytest.fail(
            f"{len(offenders)} parameter docstring problem(s) in the public API of "
            f"{source_file} (rules: tests/test_docstrings.py):\n  " + "\n  ".join(offenders),
            pytrace=False,
        )


def test_scope_is_not_empty():
    # a refactor that empties the scope (renamed __all__, say) must not pass silently
    assert len(_TODO) > 100
    assert {"hull.py", "model.py", "plot.py"} <= set(_BY_FILE)


# --- the checker's own rules ---------------------------------------------------------


def _example(u, name: str):
    """Resistance [N] at speeds ``u`` [m/s] of the regime ``name``."""


def _example_without_unit(u, thrust):
    """Speed of ``u`` at a given force."""


def _example_section(u, a, b, count, label, line):
    """Numbers.

    Parameters
    ----------
    u : float or array_like
        Speed [m/s], see [1].
    a, b : float
        Interval ends [u_a, u_b].
    count : int
        How many.
    label : str
        A name.
    line : array_like of int
        Line indices.
    """


def test_checker_rules():
    assert problems("ok", _example, "function") == []
    missing = problems("bad", _example_without_unit, "function")
    assert len(missing) == 2
    assert "unit in brackets right after ``u``" in missing[0] and "name it inline" in missing[1]
    found = problems("section", _example_section, "function")
    # a and b name no unit ([u_a, u_b] is an interval); u's [m/s] counts, [1] would not
    assert [line.split("`")[1] for line in found] == ["a", "b"]
    assert all("no unit in brackets" in line for line in found)
    assert _entries("a, b : float\n    x [N].\nc : int\n") == {
        "a": ("float", "x [N]."), "b": ("float", "x [N]."), "c": ("int", "")}


def test_callable_modules_and_model_simulate_show_their_arguments():
    # a new user's review: inspect.signature(fs.tune) was (*args, **kwargs), and
    # ship.simulate hid outputs=, reference= and the rest behind **kwargs
    import inspect

    import fuzzyship as fs

    for module, function in ((fs.tune, fs.tune.tune), (fs.simulate, fs.simulate.simulate),
                             (fs.partition, fs.partition.partition),
                             (fs.linearize, fs.linearize.linearize)):
        assert inspect.signature(module) == inspect.signature(function)
    method = list(inspect.signature(fs.SurgeModel.simulate).parameters)
    assert method[0] == "self"
    assert method[1:] == list(inspect.signature(fs.simulate.simulate).parameters)[1:]
    assert {"outputs", "reference", "uncertainty"} <= set(method)
