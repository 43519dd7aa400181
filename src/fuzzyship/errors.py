"""The fuzzyship exception family.

Every error a user can provoke is a :class:`ValueError` subclass, so ``except
ValueError`` catches them all, while the subclasses let callers catch what they mean
(the pattern of python-control's ``exception.py``).
"""

from __future__ import annotations

import decimal
import difflib
import math
import numbers
import os
import sys
import warnings
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

__all__ = [
    "install_hint",
    "FuzzyshipError",
    "ParameterError",
    "ReferenceFailure",
    "LawValueError",
    "ConfigError",
    "PerformanceWarning",
    "DomainError",
    "DomainWarning",
    "DomainExit",
    "exits_message",
    "DeprecatedSpellingWarning",
    "UnitsWarning",
    "LinearizationWarning",
    "warn_deprecated",
    "warn_at_caller",
    "check_real",
    "check_finite",
    "check_positive",
    "REAL_SCALARS",
    "check_increasing",
    "did_you_mean",
    "brief_repr",
]


class FuzzyshipError(ValueError):
    """Base class of every error raised by fuzzyship."""


class ParameterError(FuzzyshipError):
    """An argument of the public API has a bad value.

    Attributes
    ----------
    arguments : tuple of (str or None, str)
        Each problem found, as the argument it is about (None for a relation between
        several) and what is wrong, where the raiser lists several at once (hull
        particulars); empty otherwise. A config names each at its own key from them.
    """

    arguments: tuple[tuple[str | None, str], ...] = ()


class ReferenceFailure(ParameterError):
    """The exact non-linear reference (``simulate(..., reference=True)``, the tuner's
    speed objective) could not be computed: its solver failed, or used its budget of
    right-hand sides (:data:`fuzzyship.simulate.REFERENCE_CALLS`). The bounds do not need
    it.

    Parameters
    ----------
    message : str
        The whole message, with advice for the caller that raised it.
    reason : str, optional
        What happened, without advice (default: the message), for callers that give
        their own.

    Attributes
    ----------
    reason : str
        What happened, without advice for any one caller.
    """

    def __init__(self, message: str, reason: str | None = None):
        super().__init__(message)
        self.reason = message if reason is None else reason


class LawValueError(ParameterError):
    """A user's law returned a value fuzzyship cannot use (not a number, not finite),
    found by a check of fuzzyship's own around it; the message names the time already,
    so a caller that adds context adds the speed alone."""


class ConfigError(FuzzyshipError):
    """A YAML config is invalid. The message names the file, key path and value.

    Parameters
    ----------
    message : str
        What is wrong, with the bad value and what is allowed.
    file : str, optional
        The config file, prefixed to the message.
    key : str, optional
        Key path of the bad entry in the file, prefixed to the message.
    """

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None):
        self.file = file
        self.key = key
        #: Every problem found, one ConfigError each (this one alone, unless
        #: :meth:`several` built it).
        self.problems = (self,)
        where = ", ".join(p for p in (file and f"file {file!r}", key and f"key {key!r}") if p)
        super().__init__(f"{where}: {message}" if where else message)

    @classmethod
    def several(cls, problems) -> ConfigError:
        """One error reporting all ``problems`` at once: a file's, or several files'.

        Parameters
        ----------
        problems : iterable of ConfigError
            The problems found, at least one (an error that :meth:`several` built
            counts as its problems); the first is returned as itself when there is
            only one.

        Returns
        -------
        ConfigError
            With ``key`` the first problem's and ``problems`` all of them; its message
            lists at most :data:`MAX_LISTED`, one per line, each naming its file
            unless all are in one.
        """
        problems = tuple(q for p in problems for q in p.problems)
        if len(problems) == 1:
            return problems[0]
        first = problems[0]
        files = list(dict.fromkeys(p.file for p in problems))
        one_file = files[0] if len(files) == 1 else None
        lines = "\n".join(
            f"  - {str(p).removeprefix(f'file {p.file!r}, ') if one_file else p}"
            for p in problems[:MAX_LISTED])
        if len(problems) > MAX_LISTED:
            lines += f"\n  ... and {len(problems) - MAX_LISTED} more"
        count = (f"{len(problems)} problems" if one_file
                 else f"{len(problems)} problems in {len(files)} files")
        error = cls(f"{count}:\n{lines}", file=one_file)
        error.key = first.key
        error.problems = problems
        return error


#: The problems a :meth:`ConfigError.several` message lists (``problems`` holds all).
MAX_LISTED = 20


class DomainError(FuzzyshipError):
    """A speed lies outside the range where the linear bounds are valid."""


class DomainWarning(UserWarning):
    """A bounding trajectory left the speed range where its lines bound R(u)."""


class PerformanceWarning(UserWarning):
    """A slow path was taken; the message says how to get the fast one."""


class DeprecatedSpellingWarning(FutureWarning):
    """A renamed argument or value was used; the message says exactly what to write.

    The old spelling still works, with its old meaning, until it is removed (README,
    "Deprecated spellings"). A :class:`FutureWarning`, so it is shown by default.
    """


class LinearizationWarning(UserWarning):
    """A linearization of a blended line where it decreases with speed (a local dip of
    the blend between rule nodes, docs/ts_model.md): its pole is unstable where the
    ship's is not."""


class UnitsWarning(UserWarning):
    """A config loads, but its numbers look like a unit slip: a mass in tonnes given as
    kg, a force in N under ``units: {force: kN}`` (:func:`fuzzyship.config.unit_questions`).

    Nothing checks a number's unit, so the model would be wrong without a word; the
    message names the file and asks the question. Silence it with
    ``warnings.filterwarnings("ignore", category=UnitsWarning)`` for a hull that really
    is that unusual.
    """


_PACKAGE = os.path.dirname(os.path.abspath(__file__)) + os.sep


def warn_at_caller(message: str, category: type[Warning]) -> None:
    """Emit a warning attributed to the caller's own code.

    The warning points at the first frame outside the fuzzyship package, however deep
    inside it the problem was noticed, so the user sees their own line.

    Parameters
    ----------
    message : str
    category : Warning subclass
    """
    frame, level = sys._getframe(1), 2
    while frame is not None and _inside(frame.f_code):
        frame, level = frame.f_back, level + 1
    warnings.warn(message, category, stacklevel=level)


def warn_deprecated(message: str) -> None:
    """Emit a :class:`DeprecatedSpellingWarning` attributed to the caller's own code
    (:func:`warn_at_caller`), so the user sees the line to change.

    Parameters
    ----------
    message : str
        What was written and what to write instead.
    """
    warn_at_caller(message, DeprecatedSpellingWarning)


def _inside(code) -> bool:
    """Code of fuzzyship itself, or the ``__init__`` a dataclass generated for it."""
    if code.co_filename == "<string>" and code.co_name == "__init__":
        return True
    return os.path.abspath(code.co_filename).startswith(_PACKAGE)

@dataclass(frozen=True)
class DomainExit:
    """A trajectory left the speed range where its lines bound R(u).

    The record in ``result.exits`` of :func:`fuzzyship.simulate.simulate` and of
    :mod:`fuzzyship.bounds`.

    Attributes
    ----------
    scenario : int
        Index into ``u0`` (0 for a scalar run).
    trajectory : {'lower', 'upper', 'nominal', 'exact'}
        Which speed left (``'exact'``: the true ship's, from
        :func:`fuzzyship.control.range_exits` of a ``which="exact"`` plant).
    time : float
        When it crossed the range's end [s]; it may lie between two output times.
    speed : float
        The end of the range it crossed [m/s]: ``lo`` or ``hi`` of the speed range (of
        the range shifted by a current, for a line under one).
    """

    scenario: int
    trajectory: str
    time: float
    speed: float

    def __str__(self):
        return self.describe()

    def describe(self, speed_unit: tuple[str, float] = ("m/s", 1.0)) -> str:
        """The exit in words.

        Parameters
        ----------
        speed_unit : (str, float)
            The unit of its speed, ``(name, factor)`` with the factor in [m/s per unit]
            (a file's units; default SI).
        """
        name, factor = speed_unit
        return (
            f"{self.trajectory} speed of scenario {self.scenario} left the speed range at "
            f"t = {self.time:.6g} s (through its end u = {self.speed / factor:.6g} {name})"
        )


def exits_message(exits, speed_range, speed_unit: tuple[str, float] = ("m/s", 1.0),
                  pointer: str = " (see result.exits and result.valid; on_exit='clip' "
                                 "holds without warning)") -> str:
    """What :func:`fuzzyship.simulate.simulate` says of its range exits.

    Parameters
    ----------
    exits : sequence of DomainExit
    speed_range : (float, float)
        The model's speed range [m/s].
    speed_unit : (str, float)
        The unit of the speeds shown, ``(name, factor)`` with the factor in [m/s per
        unit]; default SI.
    pointer : str
        What ends the message (where to look next).
    """
    name, factor = speed_unit
    text = "; ".join(e.describe(speed_unit) for e in exits[:3]) + (
        f"; and {len(exits) - 3} more" if len(exits) > 3 else "")
    lo, hi = speed_range
    shown = [lo, hi] if factor == 1.0 else f"[{lo / factor:.6g}, {hi / factor:.6g}]"
    return (f"{text}. Speeds outside speed_range {shown} {name} are not bounded: each "
            f"trajectory is held at the end it crossed while its force points outward"
            f"{pointer}")



def brief_repr(value) -> str:
    """``repr(value)`` for a message: a huge int (beyond the floats) or a long object's
    repr cut short."""
    text = repr(value)
    if isinstance(value, int) and not isinstance(value, bool):
        return text if len(text) <= 40 else f"{text[:20]}...({len(text)} digits)"
    return text if len(text) <= 100 else f"{text[:60]}... (a {type(value).__name__})"


#: The scalar types taken as real numbers (a bool is refused separately).
REAL_SCALARS = (numbers.Real, decimal.Decimal)


def _describe(value) -> str:
    arr = np.asarray(value)
    if arr.ndim == 0:
        return repr(value)
    return f"array of shape {arr.shape}"


def _holds_bool(seq) -> bool:
    """Whether a (nested) list or tuple holds a bool anywhere, or an array of bools."""
    kinds = set(map(type, seq))
    if bool in kinds or np.bool_ in kinds:
        return True
    for item in seq:
        if isinstance(item, (list, tuple)) and _holds_bool(item):
            return True
        if isinstance(item, np.ndarray) and item.dtype.kind in "bO" and (
                item.dtype.kind == "b" or _holds_bool(item.ravel().tolist())):
            return True
    return False


def check_real(name: str, value, *, error=ParameterError) -> np.ndarray:
    """Return ``value`` as a float array, refusing non-numbers (NaN and inf pass).

    Text is a non-number even where numpy would parse it (``'1e6'``): a number given
    as a string is a mistake upstream (an unparsed file, a wrong column). So is a bool
    (``True`` is not a speed), and a masked array with masked entries (numpy would
    hand over the values under the mask). :func:`check_finite` also refuses NaN and
    inf; this is for callers that name a non-finite entry better themselves."""
    if np.ma.isMaskedArray(value):
        if np.ma.is_masked(value):
            raise error(f"{name} has {int(np.ma.count_masked(value))} masked (missing) "
                        "entries; fill or drop them first (numpy.ma.filled, compressed)")
        value = np.ma.getdata(value)
    if isinstance(value, (bool, np.bool_)):
        raise error(f"{name} must be a real number, got the bool {value!r}")
    if isinstance(value, (list, tuple)) and _holds_bool(value):
        # numpy would turn [True, 5.0] into [1.0, 5.0]
        raise error(f"{name} must be real numbers, got a bool among {_describe(value)}")
    try:
        raw = value if isinstance(value, np.ndarray) else np.asarray(value)
        if raw.dtype.kind in "USVcb":  # text, bytes, void, complex, bools
            raise TypeError
        if raw.dtype.kind == "O" and any(x is None or isinstance(x, (str, bytes, bool,
                                                                      np.bool_))
                                         for x in raw.ravel()):
            raise TypeError  # e.g. a text column of a table, a missing value or a flag
        return np.asarray(raw, dtype=float)
    except OverflowError:
        raise error(f"{name} must be finite, got a number too large for a float") from None
    except (TypeError, ValueError):
        raise error(f"{name} must be a real number or array of numbers, got "
                    f"{brief_repr(value)}") from None


def check_finite(name: str, value, *, error=ParameterError) -> np.ndarray:
    """Return ``value`` as a float array, refusing NaN, inf and non-numbers
    (:func:`check_real`)."""
    arr = check_real(name, value, error=error)
    if not np.all(np.isfinite(arr)):
        if arr.ndim == 0:
            raise error(f"{name} must be finite, got {value!r}")
        bad = arr[~np.isfinite(arr)].ravel()[0]
        raise error(f"{name} must be finite, got {_describe(value)} containing {float(bad)!r}")
    return arr


def check_positive(name: str, value, *, error=ParameterError, allow_zero: bool = False) -> float:
    """Return ``value`` as a finite float that is > 0 (or >= 0).

    Any real scalar is taken (numpy's, ``Fraction``, ``Decimal``, a 0-d array), but not
    a bool."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, REAL_SCALARS):
        raise error(f"{name} must be a real number, got {value!r} of type {type(value).__name__}")
    try:
        v = float(value)
    except OverflowError:  # an int beyond the floats
        v = math.inf
    ok = math.isfinite(v) and (v >= 0 if allow_zero else v > 0)
    if not ok:
        allowed = ">= 0" if allow_zero else "> 0"
        raise error(f"{name} must be finite and {allowed}, got {brief_repr(value)}")
    return v


def check_increasing(name: str, arr, *, error=ParameterError) -> None:
    """Refuse a 1-D array that is not strictly increasing, naming the first offender."""
    steps = np.diff(arr)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0))
        raise error(
            f"{name} must be strictly increasing, but {name}[{k + 1}] = {float(arr[k + 1])!r} "
            f"follows {name}[{k}] = {float(arr[k])!r}"
        )


def join(items: Iterable[str], word: str = "or", *, quote: bool = True) -> str:
    """``'a', 'b' or 'c'`` for error messages (``word="and"`` for all of them;
    ``quote=False`` for phrases, not names)."""
    items = [repr(i) if quote else str(i) for i in items]
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + f" {word} " + items[-1]


def did_you_mean(value, choices, *, cutoff=0.5, style=" (did you mean {!r}?)") -> str:
    """A hint naming the closest allowed choice to a misspelt ``value``, or ''; one that
    differs only in case first ('KN' is 'kN', not 'N')."""
    choices = list(choices)
    same = [c for c in choices if str(c).lower() == str(value).lower()]
    if same:
        return style.format(same[0])
    close = difflib.get_close_matches(str(value), choices, n=1, cutoff=cutoff)
    return style.format(close[0]) if close else ""


def install_hint(extra: str, *, upgrade: bool = False) -> str:
    """How to install an optional extra, from the package index or from a clone (quoted:
    brackets are a pattern to zsh)."""
    flag = "-U " if upgrade else ""
    return (f'pip install {flag}"fuzzyship[{extra}]" (from a clone of the repository: '
            f'pip install {flag}".[{extra}]")')
