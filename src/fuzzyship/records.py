"""Speed-trial records in CSV files: the file layer of :mod:`fuzzyship.fit`.

:func:`read_trial` reads one run, :func:`read_trials` several, and both return
:class:`~fuzzyship.fit.TrialRun` records in SI units; :func:`write_trial` writes one
back. Every problem is a :class:`RecordError` (a
:class:`~fuzzyship.errors.ConfigError`) naming the file, the column, the line and the
value.

The format
----------
A comma-separated file with one header line, then one line per sample::

    # Sea trial 2026-03-02, ballast, Beaufort 2     <- comments: any line starting with #
    t,u_kn,rpm
    0.0,0.02,0
    2.0,0.31,18
    ...

* ``t``: time [s], strictly increasing.
* ``u``: surge speed through the water.
* exactly one of ``thrust`` (net thrust on the hull) and ``rpm`` (shaft speed
  [rev/min]).

**Units are part of the column name**: ``<quantity>_<unit>``, with the unit names
and factors of the YAML configs (:data:`fuzzyship.config.UNITS`):

=========  ======================  ==================================================
quantity   bare name means         suffixes
=========  ======================  ==================================================
``t``      s                       ``t_s``, ``t_ms``, ``t_min``, ``t_h``
``u``      m/s                     ``u_m/s``, ``u_knots`` (``u_kn``, ``u_knot``,
                                   ``u_kt``, ``u_kts``), ``u_km/h``, ``u_mph``
``thrust`` N                       ``thrust_N``, ``thrust_kN``, ``thrust_MN``
``rpm``    rev/min                 none: the name is the unit
=========  ======================  ==================================================

A bare name means the unit in the table's second column, unless ``units=`` (a mapping
such as ``{"u": "knots"}``) declares another: ``units=`` is for bare names only, and a
name with a unit keeps its own (``fuzzyship fit`` beside a config in other units refuses
bare names, ``named=``). A unit in brackets, as spreadsheets label columns, is the same
unit: ``u [kn]`` and ``u (kn)`` mean ``u_kn``. Unit
names are case-sensitive (``kn`` is knots, ``kN`` kilonewtons). A column named like a
quantity with an unknown suffix (``u_fps``) is refused; any other column (``heading``,
``wind_speed``) is ignored. A comment line declaring units (``# units: ...``) is
refused rather than silently ignored, since this format reads units only from the
column names: keeping them there means a spreadsheet or ``pandas.read_csv`` that drops
comments cannot lose them.
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from .config import UNITS
from .errors import ConfigError, FuzzyshipError, did_you_mean, join
from .fit import MIN_RUN_SAMPLES, TrialRun
from .propulsion import rev_per_s_to_rpm, rpm_to_rev_per_s

__all__ = ["RecordError", "COLUMN_UNITS", "read_trial", "read_trials", "write_trial"]

#: Unit tables of the CSV columns: name -> {unit: factor to SI}. Speed and force are
#: the YAML configs' tables; times may be in seconds (bare ``t``), milliseconds (loggers
#: often write them), minutes or hours, and shaft speeds are in rev/min, as in the
#: configs, whatever the other units are.
COLUMN_UNITS = {
    "t": {"s": 1.0, "ms": 1.0e-3, "min": 60.0, "h": 3600.0},
    "u": UNITS["speed"],
    "thrust": UNITS["force"],
    "rpm": {"rpm": 1.0},
}

_MEANING = {
    "t": "time [s]",
    "u": "surge speed through the water",
    "thrust": "net thrust on the hull",
    "rpm": "shaft speed [rev/min]",
}


class RecordError(ConfigError):
    """A trial record is invalid. The message names the file, column, line and value.

    Attributes
    ----------
    file : str or None
    column : str or None
        The column name as the file spells it.
    line : int or None
        1-based line number in the file.
    problems : tuple of RecordError
        Every problem found, each with its own file, column and line: a file's bad
        cells, or several files' problems (:func:`read_trials`), are reported at once
        (:meth:`~fuzzyship.errors.ConfigError.several`).
    """

    def __init__(self, message: str, *, file=None, column: str | None = None,
                 line: int | None = None):
        self.file = None if file is None else str(file)
        self.column = self.key = column
        self.line = line
        self.problems = (self,)
        where = ", ".join(p for p in (self.file and f"file {self.file!r}",
                                      column and f"column {column!r}",
                                      line and f"line {line}") if p)
        FuzzyshipError.__init__(self, f"{where}: {message}" if where else message)


def _read_lines(path) -> list[str]:
    try:
        # utf-8-sig: spreadsheets often start a CSV with a byte-order mark
        return Path(path).read_text(encoding="utf-8-sig").splitlines()
    except FileNotFoundError:
        raise RecordError("file not found", file=path) from None
    except IsADirectoryError:
        raise RecordError("is a directory, not a CSV file", file=path) from None
    except UnicodeDecodeError as exc:
        raise RecordError(f"is not UTF-8 text ({exc.reason} at byte {exc.start})",
                          file=path) from None
    except OSError as exc:
        raise RecordError(f"cannot be read: {exc.strerror}", file=path) from None


def _check_units_argument(units) -> dict:
    if units is None:
        return {}
    if not isinstance(units, Mapping):
        raise RecordError(f"units must be a mapping such as {{'u': 'knots'}}, got {units!r}")
    for name, unit in units.items():
        if name not in COLUMN_UNITS:
            raise RecordError(f"units: unknown column {name!r}{did_you_mean(name, COLUMN_UNITS)}"
                              f"; allowed: {join(COLUMN_UNITS)}")
        if unit not in COLUMN_UNITS[name]:
            raise RecordError(f"units: unknown unit {unit!r} for column {name!r}"
                              f"{did_you_mean(unit, COLUMN_UNITS[name])}; allowed: "
                              f"{join(COLUMN_UNITS[name])}")
    return dict(units)


#: Other names a log may give the time and the speed.
#: A column name with its unit in brackets: ``u [kn]``, ``thrust (kN)``.
_BRACKETED = re.compile(r"(?P<base>\w+?)\s*[\[(]\s*(?P<unit>[^\]()]+?)\s*[\])]$")

_SYNONYMS = {"t": ("time", "seconds", "sec"), "u": ("speed", "stw", "sog", "v", "vel",
                                                     "velocity")}


def _synonym_hint(base: str, names) -> str:
    """`` (is 'speed_kn' the speed? name it 'u_kn')`` for a column named as logs often
    name the quantity, or ''."""
    for name in names:
        stem, sep, unit = name.partition("_")
        if stem.lower() in _SYNONYMS[base]:
            si = next(iter(COLUMN_UNITS[base]))
            what = _MEANING[base].split(" [")[0]
            if sep and unit in COLUMN_UNITS[base]:
                return f" (is {name!r} the {what}? name it {base}_{unit})"
            units = list(COLUMN_UNITS[base])
            return (f" (is {name!r} the {what}? name it {base} if it is in {si}, else "
                    f"{base}_<unit>: {join(f'{base}_{u}' for u in units[1:])})")
    return ""


def _parse_header(cells, path, line, units, named=None):
    """``{quantity: (index, column name, factor)}`` from the header cells; a quantity of
    ``named`` (quantity -> the unit a reader might assume) must carry its unit."""
    found = {}
    for i, raw in enumerate(cells):
        name = spelled = raw.strip()
        base, unit = name, None
        bracketed = _BRACKETED.match(name)
        if bracketed and bracketed["base"] in COLUMN_UNITS:
            # 'u [kn]' and 'u (kn)', as spreadsheets label columns, mean 'u_kn'
            name = f"{bracketed['base']}_{bracketed['unit']}"
        if named and name in named and name not in units:
            si = next(iter(COLUMN_UNITS[name]))
            raise RecordError(
                f"has no unit in its name, and the config's unit is {named[name]}, not "
                f"{si}: name it {name}_{named[name]} if it is in {named[name]}, or "
                f"{name}_{si} if in {si}", file=path, column=spelled, line=line)
        if name not in COLUMN_UNITS:
            base, sep, unit = name.partition("_")
            if not sep or base not in COLUMN_UNITS:
                continue  # another column: ignored
            table = COLUMN_UNITS[base]
            if base == "rpm":
                raise RecordError("the shaft-speed column 'rpm' is in rev/min and takes no "
                                  "unit (name it rpm)", file=path, column=spelled, line=line)
            if unit not in table:
                raise RecordError(
                    f"unknown unit {unit!r} for {_MEANING[base]}{did_you_mean(unit, table)}; "
                    f"allowed suffixes: {join(f'{base}_{u}' for u in table)} (rename the "
                    f"column if it is not the {_MEANING[base]})",
                    file=path, column=spelled, line=line)
        if base in found:
            raise RecordError(f"is a second {base!r} column ({_MEANING[base]}; the first is "
                              f"{found[base][1]!r}); keep one", file=path, column=spelled,
                              line=line)
        unit = unit or units.get(base) or next(iter(COLUMN_UNITS[base]))
        found[base] = (i, spelled, COLUMN_UNITS[base][unit])
    names = [c.strip() for c in cells]
    for base in ("t", "u"):
        if base not in found:
            suffixes = join(f"{base}_{u}" for u in COLUMN_UNITS[base])
            hint = did_you_mean(base, names) or _synonym_hint(base, names)
            raise RecordError(
                f"missing column {base!r} ({_MEANING[base]}: {base!r} or {suffixes}); "
                f"the header has {join(names, 'and')}{hint}",
                file=path, line=line)
    if "thrust" in found and "rpm" in found:
        raise RecordError(
            f"has both thrust ({found['thrust'][1]!r}) and rpm ({found['rpm'][1]!r}); "
            "keep one: with rpm the fit takes the propeller's thrust at the simulated speed",
            file=path, line=line)
    if "thrust" not in found and "rpm" not in found:
        hint = next((h for h in (did_you_mean(n, ["thrust", "thrust_N", "thrust_kN", "rpm"])
                                 for n in names) if h), "")
        raise RecordError(
            f"needs a 'thrust' column ('thrust' [N], 'thrust_N', 'thrust_kN' or 'thrust_MN') "
            f"or an 'rpm' column [rev/min]; the header has {join(names, 'and')}{hint}",
            file=path, line=line)
    return found


def read_trial(path, units: Mapping[str, str] | None = None, *,
               named: Mapping[str, str] | None = None) -> TrialRun:
    """Read one speed-trial run from a CSV file.

    Parameters
    ----------
    path : str or path-like
        The CSV file (format in the module docstring): columns ``t``, ``u`` and
        ``thrust`` or ``rpm``, units in the column names.
    units : mapping, optional
        Units of bare column names, such as ``{"u": "knots", "thrust": "kN"}``.
    named : mapping, optional
        Columns that must carry their unit in the name (unless ``units`` gives it),
        each with the unit a reader might take a bare name for, such as
        ``{"u": "knots"}``: ``fuzzyship fit`` beside a knots config refuses a bare ``u``
        rather than guess between m/s and knots.

    Returns
    -------
    TrialRun
        Time [s], speed [m/s] and thrust [N] or shaft speed [rev/s], named after the
        file.

    Raises
    ------
    RecordError
        File missing or unreadable; a missing, duplicated or unit-less column; a
        non-numeric, empty or non-finite cell; a row with the wrong number of cells;
        a time that does not increase; fewer than 3 data rows.
    """
    units = _check_units_argument(units)
    lines = _read_lines(path)
    header = None
    rows = []  # (line number, cells)
    for number, text in enumerate(lines, start=1):
        stripped = text.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            body = stripped.lstrip("#").strip().lower()
            if body.startswith("units"):
                raise RecordError(
                    f"declares units in a comment ({stripped!r}); this format reads them "
                    "from the column names, such as 'u_kn' and 'thrust_kN', or from "
                    "units=", file=path, line=number)
            continue
        cells = next(csv.reader([text]))
        if header is None:
            header = (number, cells)
        else:
            rows.append((number, cells))
    if header is None:
        raise RecordError("holds no header line (columns t, u and thrust or rpm)", file=path)
    header_line, header_cells = header
    columns = _parse_header(header_cells, path, header_line, units, named)
    if len(rows) < MIN_RUN_SAMPLES:
        raise RecordError(f"has {len(rows)} data row(s); a run needs at least "
                          f"{MIN_RUN_SAMPLES}", file=path)
    data = {base: np.empty(len(rows)) for base in columns}
    problems = []
    for k, (number, cells) in enumerate(rows):
        if len(cells) != len(header_cells):
            problems.append(RecordError(
                f"has {len(cells)} cells but the header (line {header_line}) has "
                f"{len(header_cells)} columns", file=path, line=number))
            continue
        for base, (i, name, _) in columns.items():
            cell = cells[i].strip()
            value = math.nan
            if not cell:
                problems.append(RecordError("is empty; every sample needs a number",
                                            file=path, column=name, line=number))
            else:
                try:
                    value = float(cell)
                except ValueError:
                    problems.append(RecordError(f"{cell!r} is not a number", file=path,
                                                column=name, line=number))
                else:
                    if not math.isfinite(value):
                        problems.append(RecordError(f"{cell!r} is not a finite number",
                                                    file=path, column=name, line=number))
            data[base][k] = value
    t_name, t_factor = columns["t"][1:]
    t_unit = next(u for u, f in COLUMN_UNITS["t"].items() if f == t_factor)
    times = data["t"]
    for k in range(1, times.size):  # NaN (a bad cell, reported above) compares False
        if times[k] <= times[k - 1]:
            problems.append(RecordError(
                f"time {float(times[k])!r} {t_unit} does not increase on "
                f"{float(times[k - 1])!r} {t_unit} at "
                f"line {rows[k - 1][0]}; times must increase strictly", file=path,
                column=t_name, line=rows[k][0]))
    if problems:
        raise RecordError.several(problems)
    si = {base: data[base] * factor for base, (_, _, factor) in columns.items()}
    try:
        if "rpm" in si:
            return TrialRun(si["t"], si["u"], shaft_speed=rpm_to_rev_per_s(si["rpm"]),
                            name=str(path))
        return TrialRun(si["t"], si["u"], thrust=si["thrust"], name=str(path))
    except FuzzyshipError as exc:  # pragma: no cover - every check is made above
        raise RecordError(str(exc), file=path) from None


def read_trials(paths: Sequence, units: Mapping[str, str] | None = None, *,
                named: Mapping[str, str] | None = None) -> tuple[TrialRun, ...]:
    """Read several runs, one CSV file each, as :func:`read_trial` reads one.

    Parameters
    ----------
    paths : sequence of str or path-like
        The CSV files, at least one.
    units : mapping, optional
        Units of bare column names, such as ``{"u": "knots", "thrust": "kN"}``, for
        every file (see :func:`read_trial`).
    named : mapping, optional
        Columns that must carry their unit in the name (see :func:`read_trial`).

    Returns
    -------
    tuple of TrialRun
        In the order of ``paths``, ready for :func:`fuzzyship.fit.fit_trial`.
    """
    if isinstance(paths, (str, bytes, Path)) or not isinstance(paths, Sequence):
        raise RecordError(f"paths must be a list of CSV files, got {paths!r}; use read_trial "
                          "for one file")
    if len(paths) == 0:
        raise RecordError("paths is empty; give at least one CSV file")
    units = _check_units_argument(units)
    runs, problems = [], []
    for path in paths:  # every file is read, so all their problems show at once
        try:
            runs.append(read_trial(path, units, named=named))
        except RecordError as exc:
            problems.append(exc)
    if problems:
        raise RecordError.several(problems)
    return tuple(runs)


def write_trial(run: TrialRun, path, units: Mapping[str, str] | None = None,
                comment: str | None = None) -> Path:
    """Write a run as a CSV file that :func:`read_trial` reads back.

    Parameters
    ----------
    run : TrialRun
        The run, in SI units.
    path : str or path-like
        The file to write (overwritten).
    units : mapping, optional
        Units to write in, such as ``{"u": "knots", "thrust": "kN"}``; they go into the
        column names. SI by default.
    comment : str, optional
        Text for comment lines at the top (each line prefixed with ``#``).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    if not isinstance(run, TrialRun):
        raise RecordError(f"run must be a TrialRun, got {run!r}")
    units = _check_units_argument(units)
    kind = "rpm" if run.uses_propeller else "thrust"
    values = {"t": run.time, "u": run.speed,
              kind: rev_per_s_to_rpm(run.shaft_speed) if run.uses_propeller else run.thrust}
    names, columns = [], []
    for base, series in values.items():
        unit = units.get(base, next(iter(COLUMN_UNITS[base])))
        names.append(base if base == "rpm" or base not in units else f"{base}_{unit}")
        columns.append(np.asarray(series) / COLUMN_UNITS[base][unit])
    text = "".join(f"# {line}\n" for line in (comment.splitlines() if comment else []))
    text += ",".join(names) + "\n"
    for row in zip(*columns, strict=True):
        text += ",".join(repr(float(v)) for v in row) + "\n"
    path = Path(path)
    path.write_text(text, encoding="utf-8")
    return path
