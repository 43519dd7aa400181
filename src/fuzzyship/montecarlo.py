"""Monte Carlo at scale: many members of a ship family, each with its guaranteed bounds.

:func:`monte_carlo` runs ``n`` scenarios of one model: a start speed, a thrust (or shaft
speed) and point values of the interval parameters of :mod:`fuzzyship.uncertainty` per
scenario. A point interval ``low == high`` makes each scenario one member of the family,
so each scenario's bounds enclose that one ship's exact speed. The scenarios are cut
into chunks of ``chunk_size``, and each chunk is one call of
:func:`fuzzyship.simulate.simulate` with ``outputs="summary"`` (or ``"final"``).

Where the chunks run:

* **in this process**, one after another (the default; the engine already runs each
  chunk's scenarios in parallel on every core);
* **lazily**, when any per-scenario input is a ``dask.array``: every returned array is
  then a dask array, and nothing runs until it is computed
  (:meth:`MonteCarloResult.compute` computes them all in one pass);
* **on a dask.distributed cluster**, with ``client=``: the model is sent to every worker
  once (``client.scatter``), each chunk is a task, and the results come back as they
  finish (with a tqdm progress bar for ``progress=True``). Each worker process loads the
  compiled engine from numba's on-disk cache once, on its first chunk.

The engine integrates each trajectory on its own clock, so a scenario's result does not
depend on which other scenarios share its chunk: every path gives, bit for bit, the
numbers of one :func:`~fuzzyship.simulate.simulate` call over all scenarios
(``tests/test_montecarlo.py``). Per-scenario programmes (thrust samples of shape
``(n, len(t))``, a :class:`~fuzzyship.programme.Programme` with one row per scenario)
keep this too: their corners, where every trajectory's steps end, are found once over
all scenarios and given to every chunk. The one exception is a per-scenario shaft-speed
programme that passes through zero. The engine also ends steps where any scenario's
shaft speed crosses zero, and a chunk sees only its own scenarios' crossings. Such
results then differ from one call within the integration's tolerance (2.7e-5 m/s in an
example); the bounds of each hold, with their own margins.

dask and distributed are the optional extra ``scale`` (``pip install
"fuzzyship[scale]"``), imported only here and only when used. This module does no file
I/O: :meth:`MonteCarloResult.table` gives the columns, and ``fuzzyship montecarlo``
writes them.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import re
import sys
import threading
import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .blend import TRAJECTORIES
from .controllers import SpeedFeedback
from .errors import (
    DomainExit,
    DomainWarning,
    FuzzyshipError,
    ParameterError,
    check_finite,
    check_real,
    install_hint,
    join,
)
from .programme import Programme, kept_corners, shaft_speed_argument
from .progress import progress_bar
from .propulsion import within_max_shaft_speed
from .simulate import Lines, check_times, simulate
from .uncertainty import KEYS, QUANTITIES, Uncertainty, check_keys

__all__ = ["monte_carlo", "MonteCarloResult", "draw_scenarios", "SCALE_EXTRA", "OUTPUTS",
           "CHUNK_SIZE", "RESULT_BYTES"]

#: How to install what the lazy and distributed paths need.
SCALE_EXTRA = install_hint("scale")

#: The outputs a Monte Carlo run may keep (never every output time).
OUTPUTS = ("summary", "final")

# rows of the float block that one chunk returns, one column per scenario
_FINAL, _MIN, _MAX, _EXIT_T, _EXIT_U = 0, 3, 6, 9, 12
_MARGIN, _OK, _STEPS, _RIGOROUS = 15, 16, 17, 20  # the steps take rows 17 to 19
_NROWS = 21

#: Bytes a result keeps per scenario (``_NROWS`` floats); a chunk being run needs about
#: 1 kB per scenario more, while it runs.
RESULT_BYTES = 8 * _NROWS

# one simulate at a time per process: the engine already uses every core, and numba's
# workqueue threading layer must not be entered from two threads at once (dask's
# threaded scheduler would); warnings.catch_warnings is not thread-safe either
_ENGINE_LOCK = threading.Lock()

# what each parameter may be, for messages that name the scenario (cf. Uncertainty)
_DOMAINS = {
    "resistance_factor": (lambda v: v > 0.0, "> 0"),
    "mass": (lambda v: v > 0.0, "> 0"),
    "wake_fraction": (lambda v: (v >= 0.0) & (v < 1.0), "in [0, 1)"),
    "thrust_deduction": (lambda v: (v >= 0.0) & (v < 1.0), "in [0, 1)"),
}


# -- the result -------------------------------------------------------------------------


@dataclass(frozen=True, eq=False, repr=False)
class MonteCarloResult:
    """Per-scenario outcomes of :func:`monte_carlo`; every array has ``n`` columns.

    The arrays are numpy arrays, or dask arrays when the inputs were (then
    :attr:`lazy` is True and :meth:`compute` returns the numpy result).

    Attributes
    ----------
    model : SurgeModel
    t : ndarray
        The output times [s] the summary was taken over.
    outputs : str
        ``"summary"`` or ``"final"``.
    final : Lines
        Speeds [m/s] at ``t[-1]``: nominal and the widened bounds, each ``(n,)``.
    minimum, maximum : Lines or None
        Smallest and largest value [m/s] of each line over the output times and the
        integration's step ends (None for ``outputs="final"``).
    exit_time : ndarray, shape (3, n)
        When each line (rows in :data:`fuzzyship.blend.LINE_NAMES` order: nominal,
        lower bound, upper bound) left the speed range [s]; ``inf`` where it did not.
    exit_speed : ndarray, shape (3, n)
        The end of the range crossed at that exit [m/s] (:class:`DomainExit`'s
        ``speed``); NaN where there was none.
    numerical_margin : ndarray, shape (n,)
        The largest integration-error margin of the run [m/s], by which the bounds are
        widened.
    ok : ndarray of bool, shape (n,)
        True where neither bound left the speed range: that scenario's enclosure holds.
    steps : ndarray of int, shape (3, n)
        Integration steps per line and scenario.
    rigorous : ndarray of bool, shape (n,)
        True where the bounds' numerical margin is proved: ``simulate``'s
        ``rigorous`` for the scenario's chunk, so a reason in one scenario marks its whole
        chunk (on the safe side; a smaller ``chunk_size`` tells them apart). With
        ``ok``, the enclosure is a proof.
    rigour : str
        Why some scenarios' bounds are not a proof (``simulate``'s ``rigour`` of each
        such chunk, scenarios numbered over the whole run), or "" when all are. For a
        lazy result, a dask array of the chunks' reasons until :meth:`compute` joins
        them. A callable thrust with jumps between the outputs needs ``breakpoints=``
        (:func:`monte_carlo`); its margin is then still an estimate.
    inputs : dict
        The per-scenario inputs, ``(n,)`` each: ``u0`` [m/s], ``thrust`` [N] or
        ``shaft_speed`` [rev/s] when given one per scenario, and each ``params`` key (a point) or
        ``<key>_low`` and ``<key>_high`` (an interval).
    """

    model: object
    t: np.ndarray
    outputs: str
    final: Lines
    minimum: Lines | None
    maximum: Lines | None
    exit_time: object
    exit_speed: object
    numerical_margin: object
    ok: object
    steps: object
    inputs: dict
    rigorous: object
    rigour: object = ""

    @property
    def n(self) -> int:
        """Number of scenarios."""
        return int(self.ok.shape[0])

    @property
    def lazy(self) -> bool:
        """True when the arrays are dask arrays that have not been computed."""
        return _is_dask(self.ok)

    @property
    def all_ok(self) -> bool:
        """True when every scenario's enclosure holds."""
        return bool(np.all(self._numpy("all_ok").ok))

    @property
    def exits(self) -> tuple[DomainExit, ...]:
        """Every line that left the speed range, as :func:`~fuzzyship.simulate.simulate`
        reports them: lower, then upper, then nominal exits, by scenario."""
        res = self._numpy("exits")
        exits = []
        for name in ("lower", "upper", "nominal"):
            k = TRAJECTORIES.index(name)
            for i in np.flatnonzero(np.isfinite(res.exit_time[k])):
                exits.append(DomainExit(int(i), name, float(res.exit_time[k, i]),
                                        float(res.exit_speed[k, i])))
        return tuple(exits)

    def _numpy(self, what):
        if self.lazy:
            raise ParameterError(f"{what} needs the computed result: call result.compute() "
                                 "first (the inputs were dask arrays)")
        return self

    def __repr__(self):
        if _is_dask(self.ok):
            ok = "lazy"
        else:
            proved = int(np.count_nonzero(self.rigorous))
            ok = (f"{int(np.count_nonzero(self.ok))} ok, "
                  + ("rigorous" if proved == self.n else f"{proved} rigorous"))
        return (f"MonteCarloResult(outputs={self.outputs!r}, scenarios={self.n}, {ok}, "
                f"model={getattr(self.model, 'name', '?')!r})")

    def compute(self, **kwargs) -> MonteCarloResult:
        """The result with numpy arrays: every dask array computed in one pass (each chunk
        runs once). ``kwargs`` go to :func:`dask.compute` (``scheduler=...``). A result
        that is not lazy is returned as it is."""
        if not self.lazy:
            return self
        dask = _require("dask")
        names = ("final", "minimum", "maximum", "exit_time", "exit_speed",
                 "numerical_margin", "ok", "steps", "inputs", "rigorous", "rigour")
        values = dask.compute(*(getattr(self, k) for k in names), **kwargs)
        done = dict(zip(names, values, strict=True))
        done["rigour"] = _joined_reasons(np.ravel(done["rigour"]).tolist())
        for k in ("final", "minimum", "maximum"):
            if done[k] is not None:
                done[k] = Lines(*done[k])
        result = dataclasses.replace(self, **done)
        _warn_of_exits(result, stacklevel=3)  # as an in-process run warns
        return result

    def table(self) -> dict:
        """The per-scenario columns, in order: ``scenario``, the :attr:`inputs` (their
        names with their SI units: ``u0_m_s``, ``thrust_N``, ``mass_kg`` (the total
        mass, added mass included, as :class:`~fuzzyship.uncertainty.Uncertainty`'s
        ``mass``), ``current_low_m_s``; factors bare, ``resistance_factor``), final, minimum and
        maximum of each line (``final_nominal_m_s``, ..., ``max_upper_m_s``),
        ``numerical_margin_m_s``, ``ok`` and ``rigorous``. Values are the arrays
        themselves (dask arrays for a lazy result)."""
        units = {"u0": "u0_m_s", "thrust": "thrust_N", "shaft_speed": "shaft_speed_rev_s"}
        cols = {"scenario": np.arange(self.n)}
        for key, value in self.inputs.items():
            # an interval parameter's name carries its SI unit too (mass_kg, mass_low_kg)
            stem = key.removesuffix("_low").removesuffix("_high")
            suffix = _SI_SUFFIX.get(QUANTITIES.get(stem), "")
            cols[units.get(key, key + suffix)] = value
        for what in ("final", "minimum", "maximum"):
            lines = getattr(self, what)
            if lines is None:
                continue
            short = {"final": "final", "minimum": "min", "maximum": "max"}[what]
            for name, value in zip(Lines._fields, lines, strict=True):
                cols[f"{short}_{name}_m_s"] = value
        cols["numerical_margin_m_s"] = self.numerical_margin
        cols["ok"] = self.ok
        cols["rigorous"] = self.rigorous
        return cols

    def plot(self, ax=None, **kwargs):
        """Histograms of the final speeds; see :func:`fuzzyship.plot.plot_final_histogram`.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; the current pyplot Axes if None.
        **kwargs
            Passed to :func:`fuzzyship.plot.plot_final_histogram`.
        """
        from .plot import plot_final_histogram

        return plot_final_histogram(self.compute(), ax=ax, **kwargs)


#: Scenarios per chunk by default: 100,000 scenarios ran as fast in chunks of 10,000 as
#: in one (10.2 against 11.0 s, container ship, 2-core EPYC), and the progress bar
#: moves ten times.
CHUNK_SIZE = 10_000

#: The SI unit of each quantity of :data:`fuzzyship.uncertainty.QUANTITIES`, as a
#: column name's suffix.
_SI_SUFFIX = {"mass": "_kg", "force": "_N", "speed": "_m_s"}


# -- optional packages -------------------------------------------------------------------


def _require(module: str):
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        what = {"dask": "dask", "dask.array": "dask[array]", "distributed": "distributed",
                "tqdm": "tqdm"}.get(module, module)
        raise ImportError(
            f"fuzzyship.monte_carlo needs {what} for this (lazy dask arrays, a "
            f"dask.distributed client or a progress bar): {SCALE_EXTRA}"
        ) from exc


def _is_dask(x) -> bool:
    # nothing can be a dask array unless dask.array has been imported
    da = sys.modules.get("dask.array")
    return da is not None and isinstance(x, da.Array)



def _bar(progress, total):
    return progress_bar(progress, total=total, desc="monte carlo", unit="scenario")


# -- inputs ---------------------------------------------------------------------------


def _array(label, value):
    """``value`` as a float array (a dask array stays one), at most 1-D per end."""
    if _is_dask(value):
        arr = value
    else:
        arr = check_real(label, value)  # bools, text and masked entries refused
    if arr.ndim > 1:
        raise ParameterError(
            f"{label} must be a number or one value per scenario (shape (n,)), got shape "
            f"{arr.shape}"
        )
    if arr.ndim == 1 and _is_dask(arr) and math.isnan(arr.shape[0]):
        raise ParameterError(f"{label} is a dask array of unknown length: call "
                             ".compute_chunk_sizes() on it first")
    return arr


def _params(params) -> dict:
    """``{key: (low, high, is_point)}`` from the ``params`` mapping."""
    if params is None:
        return {}
    if not isinstance(params, Mapping):
        raise ParameterError(
            f"params must be a mapping with keys {join(KEYS)}, got {type(params).__name__}"
        )
    check_keys(params, "params")
    out = {}
    for key, value in params.items():
        label = f"params[{key!r}]"
        if isinstance(value, tuple):
            if len(value) != 2:
                raise ParameterError(
                    f"{label} as a tuple must be an interval (low, high), each a number or "
                    f"one per scenario; got {len(value)} items"
                )
            low, high = _array(f"{label} low", value[0]), _array(f"{label} high", value[1])
            out[key] = (low, high, False)
            continue
        if not _is_dask(value) and np.ndim(value) == 2 and np.shape(value)[0] == 2:
            if np.shape(value)[1] == 2:
                # (low, high) rows of two scenarios, or one (low, high) row per scenario?
                raise ParameterError(
                    f"{label} of shape (2, 2) is ambiguous: rows (low, high) of two "
                    "scenarios, or a (low, high) row for each of two; give a tuple (low, "
                    "high) of arrays (one value per scenario each)")
            both = check_real(label, value)  # rows (low, high)
            out[key] = (both[0], both[1], False)
            continue
        if not _is_dask(value) and np.ndim(value) == 2:
            raise ParameterError(
                f"{label} must be a number, one value per scenario (shape (n,)), rows "
                f"(low, high) of shape (2, n), or a tuple (low, high); got shape "
                f"{np.shape(value)} (one (low, high) per row is np.transpose of (2, n))")
        point = _array(label, value)
        out[key] = (point, point, True)
    return out


def _scenario_count(sized) -> int:
    """The common length of the per-scenario inputs ``[(label, array), ...]``."""
    lengths = [(label, int(a.shape[0])) for label, a in sized if a is not None and a.ndim == 1]
    if not lengths:
        raise ParameterError("u0 must have shape (n,): one start speed [m/s] per scenario "
                             "(or give thrust, shaft_speed or params of shape (n,))")
    label0, n = lengths[0]
    for label, size in lengths[1:]:
        if size != n:
            raise ParameterError(
                f"{label} has {size} values, but {label0} has {n}: every per-scenario "
                "input needs one value per scenario"
            )
    return n


@dataclass(frozen=True)
class _Shared:
    """A per-scenario piecewise-linear programme whose corners are shared by all scenarios.

    ``columns`` indexes ``values``' columns: the corners the full run keeps, each inner
    one that is not already half of a jump given twice. A duplicated time is a jump of
    height zero, which every chunk keeps as a corner, so each chunk's steps end exactly
    where those of one run over all scenarios do.
    """

    times: np.ndarray
    values: np.ndarray
    columns: np.ndarray

    def chunk(self, a, b) -> Programme:
        return Programme(self.times[self.columns], self.values[a:b][:, self.columns])


def _shared(times, values) -> _Shared:
    # the same corners programme.kept_corners keeps for all rows together
    kept = np.flatnonzero(kept_corners(times, values))
    columns = []
    for p, j in enumerate(kept):
        columns.append(j)
        inner = 0 < p < kept.size - 1
        if inner and times[j] != times[kept[p - 1]] and times[j] != times[kept[p + 1]]:
            columns.append(j)
    return _Shared(times, values, np.asarray(columns, dtype=np.int64))


def _drive(name, value, t):
    """``(kind, what)`` for ``thrust`` or ``shaft_speed``: ``pass`` (the same for every
    chunk), ``slice`` (one constant per scenario) or ``shared`` (a per-scenario
    programme)."""
    if value is None:
        return "pass", None
    if isinstance(value, Programme):
        if value.values.ndim == 2 and value.values.shape[0] > 1:
            return "shared", _shared(np.asarray(value.times), np.asarray(value.values))
        return "pass", value
    if isinstance(value, SpeedFeedback) or callable(value):
        return "pass", value
    if _is_dask(value):
        if value.ndim == 0:
            return "pass", float(value.compute())
        if value.ndim != 1:
            raise ParameterError(
                f"{name} as a dask array must have shape (n,), one constant per scenario, "
                f"got {value.shape}; per-scenario programmes need numpy arrays (their "
                "corners are found over all scenarios at once)"
            )
        return "slice", _array(name, value)
    try:
        arr = check_real(name, value)  # bools, text and masked entries refused
    except ParameterError as exc:
        raise ParameterError(f"{exc} (or give a Programme or a callable)") from None
    if arr.ndim == 0:
        return "pass", value
    if arr.ndim == 1:
        return "slice", arr
    if arr.ndim == 2 and arr.shape[1] == 1 and t.size != 1:  # one per scenario, a column
        return "slice", arr[:, 0]
    if arr.ndim == 2 and arr.shape[0] == 1:
        return "pass", value
    if arr.ndim == 2 and arr.shape[1] == t.size:
        if not np.all(np.isfinite(arr)):
            raise ParameterError(f"{name} samples must be finite")
        return "shared", _shared(t, arr)
    raise ParameterError(
        f"{name} must be a number, one per scenario (n,) or (n, 1), samples over t "
        f"(n, {t.size}) or (1, {t.size}), a Programme or a callable; got shape {arr.shape}"
    )


def _at(kind, what, a, b):
    """What one chunk ``[a, b)`` gets for a drive."""
    if kind == "slice":  # one constant per scenario: a column, never read as samples
        return what[a:b][:, None]
    if kind == "shared":
        return what.chunk(a, b)
    return what


def _slice(x, a, b):
    return x[a:b] if np.ndim(x) == 1 else x


def _intervals(model, params, n) -> dict:
    """Each chunk's ``Uncertainty`` intervals over all scenarios: the model's own, with
    the keys of ``params`` replaced by their per-scenario values."""
    out = {}
    base = model.uncertainty
    if base is not None:
        for key in KEYS:
            iv = getattr(base, key)
            if iv is not None:
                for end in iv:
                    if end.ndim == 1 and end.shape[0] != n:
                        raise ParameterError(
                            f"model.uncertainty {key} is given for {end.shape[0]} scenarios, "
                            f"but there are {n}"
                        )
                out[key] = (iv[0], iv[1])
    for key, (low, high, _) in params.items():
        out[key] = (low, high)
    return out


def _check_values(model, params: dict, start: int) -> None:
    """Refuse non-finite, inverted or out-of-domain values, naming key, scenario and value;
    and values outside ``model.uncertainty``, whose family the scenarios are drawn from."""
    base = model.uncertainty
    for key, (low, high, point) in params.items():
        low, high = np.broadcast_arrays(np.asarray(low, dtype=float),
                                        np.asarray(high, dtype=float))

        def where(ok, key=key, low=low, high=high, point=point):
            i = int(np.flatnonzero(~ok)[0])
            index = f"[{start + i}]" if low.ndim else ""
            lo_i, hi_i = float(low.ravel()[i]), float(high.ravel()[i])
            value = f"{lo_i!r}" if point else f"({lo_i!r}, {hi_i!r})"
            return f"params[{key!r}]{index} = {value}"

        ok = np.isfinite(low) & np.isfinite(high)
        if not np.all(ok):
            raise ParameterError(f"{where(ok)} must be finite ({KEYS[key]})")
        ok = low <= high
        if not np.all(ok):
            raise ParameterError(f"{where(ok)} is inverted: low must be <= high")
        if key in _DOMAINS:
            test, what = _DOMAINS[key]
            ok = test(low) & test(high)
            if not np.all(ok):
                raise ParameterError(f"{where(ok)} must be {what} ({KEYS[key]})")
        iv = None if base is None else getattr(base, key)
        if iv is not None:
            b_lo, b_hi = (np.broadcast_to(_slice(e, start, start + low.size), low.shape)
                          for e in iv)
            ok = (low >= b_lo) & (high <= b_hi)
            if not np.all(ok):
                i = int(np.flatnonzero(~ok)[0])
                raise ParameterError(
                    f"{where(ok)} lies outside the model's uncertainty interval {key} = "
                    f"[{float(b_lo.ravel()[i])!r}, {float(b_hi.ravel()[i])!r}]: draw the "
                    "scenarios inside the family, or run dataclasses.replace(model, "
                    "uncertainty=None)"
                )


def _check_structure(model, intervals: dict, u0) -> None:
    """The checks of :meth:`Uncertainty.check` (propeller keys, current) on the interval
    enclosing every scenario's, so that a message shows two numbers, not n."""
    if not intervals:
        return
    enclosing = Uncertainty(**{k: (float(np.min(lo)), float(np.max(hi)))
                               for k, (lo, hi) in intervals.items()})
    u0 = np.asarray(u0, dtype=float)
    if "current" in intervals and u0.size:
        # check asks whether some start u0 - c_hi is below the range: against the
        # enclosing c_hi, this start gives the smallest u0 - c_hi of the scenarios
        c_hi = np.asarray(intervals["current"][1], dtype=float)
        u0 = np.array([float(np.min(u0 - c_hi)) + float(np.max(c_hi))])
    enclosing.check(model, u0)


# -- one chunk ---------------------------------------------------------------------------


def _renumbered(message: str, start: int) -> str:
    """A chunk's message with its scenarios numbered over the whole run: simulate
    numbers a chunk's scenarios from 0."""
    if not start:
        return message
    return re.sub(r"\bscenario (\d+)\b", lambda m: f"scenario {start + int(m.group(1))}",
                  message)


def _joined_reasons(reasons) -> str:
    """The chunks' distinct rigour reasons as one text ("" when every chunk is proved)."""
    distinct = []
    for reason in reasons:
        if reason and reason not in distinct:
            distinct.append(reason)
    if len(distinct) > 3:
        distinct = distinct[:3] + [f"and {len(distinct) - 3} more chunks' reasons"]
    return "; ".join(distinct)


def _run_chunk(model, t, outputs, start, total, u0, thrust, shaft_speed, intervals, params,
               breakpoints=None, max_step=None):
    """Scenarios ``[start, start + len(u0))`` as one simulate call: ``(_NROWS, m)`` floats
    and the run's rigour reason ("" when its margin is proved).

    ``intervals`` are the chunk's Uncertainty intervals; ``params`` the chunk's own part
    of them as ``{key: (low, high, is_point)}``, checked here (again, for lazy inputs).
    """
    u0 = np.asarray(u0, dtype=float)
    m = u0.size
    out = np.full((_NROWS, m), np.nan)
    if m == 0:
        return out, ""
    try:
        params = {k: (np.asarray(lo, dtype=float), np.asarray(hi, dtype=float), point)
                  for k, (lo, hi, point) in params.items()}
        _check_values(model, params, start)
        intervals = {k: (np.asarray(lo, dtype=float), np.asarray(hi, dtype=float))
                     for k, (lo, hi) in intervals.items()}
        _check_structure(model, intervals, u0)
        unc = Uncertainty(**intervals) if intervals else None
        with _ENGINE_LOCK, warnings.catch_warnings():
            # exits are returned per scenario; monte_carlo warns once for the whole run
            warnings.simplefilter("ignore", DomainWarning)
            res = simulate(model, thrust, t, u0, shaft_speed=shaft_speed, outputs=outputs,
                           uncertainty=unc, breakpoints=breakpoints, max_step=max_step)
    except FuzzyshipError as exc:
        if m == total:
            raise
        raise type(exc)(f"in scenarios {start} to {start + m - 1}: "
                        f"{_renumbered(str(exc), start)}") from exc
    out[_FINAL:_FINAL + 3] = res.final
    if res.minimum is not None:
        out[_MIN:_MIN + 3] = res.minimum
        out[_MAX:_MAX + 3] = res.maximum
    out[_EXIT_T:_EXIT_T + 3] = np.inf
    ok = np.ones(m)
    for e in res.exits:
        k = TRAJECTORIES.index(e.trajectory)
        out[_EXIT_T + k, e.scenario] = e.time
        out[_EXIT_U + k, e.scenario] = e.speed
        if e.trajectory != "nominal":
            ok[e.scenario] = 0.0
    out[_MARGIN] = res.numerical_margin
    out[_OK] = ok
    out[_STEPS:_STEPS + 3] = res.steps
    out[_RIGOROUS] = 1.0 if res.rigorous else 0.0
    return out, _renumbered(res.rigour, start)


def _unpack(model, t, outputs, block, inputs, rigour) -> MonteCarloResult:
    summary = outputs == "summary"

    def lines(row):
        return Lines(block[row], block[row + 1], block[row + 2])

    return MonteCarloResult(
        model=model, t=t, outputs=outputs, final=lines(_FINAL),
        minimum=lines(_MIN) if summary else None, maximum=lines(_MAX) if summary else None,
        exit_time=block[_EXIT_T:_EXIT_T + 3], exit_speed=block[_EXIT_U:_EXIT_U + 3],
        numerical_margin=block[_MARGIN], ok=block[_OK] > 0.5,
        steps=block[_STEPS:_STEPS + 3].astype(np.int64), inputs=inputs,
        rigorous=block[_RIGOROUS] > 0.5, rigour=rigour)


# -- the entry point -------------------------------------------------------------------


def monte_carlo(model, t, *, u0, thrust=None, shaft_speed=None, params=None,
                outputs="summary", chunk_size=None, client=None, progress=False,
                rpm=None, breakpoints=None, max_step=None) -> MonteCarloResult:
    """Run ``n`` scenarios of ``model``, each with its own inputs and guaranteed bounds.

    Parameters
    ----------
    model : SurgeModel
    t : array_like
        Output times [s], strictly increasing; the summary is taken over them and the
        integration's step ends (``[0, T]`` suffices).
    u0 : array_like, shape (n,)
        Start speed of each scenario [m/s] (a number is the same for all, if another
        input gives ``n``).
    thrust : float, array_like, Programme, SpeedFeedback or callable, optional
        As for :func:`~fuzzyship.simulate.simulate`: shape ``(n,)`` is one constant
        thrust [N] per scenario; samples ``(n, len(t))`` and a Programme with ``n``
        rows are one programme per scenario (for a shaft speed passing through zero, not
        bit for bit: see the module's notes); everything else (a number, ``(1,
        len(t))`` samples, a one-row Programme, a SpeedFeedback, a ``numba.njit``
        function, a callable) is the same for every scenario and passed on unchanged.
    shaft_speed : like thrust, optional
        Shaft speed [rev/s] instead of ``thrust`` (not a SpeedFeedback); needs
        ``model.propeller``.
    params : mapping, optional
        Keys of :data:`fuzzyship.uncertainty.KEYS`. A value of shape ``(n,)`` is each
        scenario's point value, so each scenario is one ship of the family; a tuple
        ``(low, high)`` (or an array of shape ``(2, n)``) is an interval per scenario.
        Keys not given keep ``model.uncertainty``'s intervals, and the values of those
        given must lie inside them.
    outputs : {'summary', 'final'}
        Final value, minimum and maximum of each line, or the final value only.
    chunk_size : int, optional
        Scenarios per :func:`~fuzzyship.simulate.simulate` call (and per dask task);
        default :data:`CHUNK_SIZE`. A chunk needs about 1 kB per scenario while it runs;
        the result keeps :data:`RESULT_BYTES` (168) bytes per scenario. The progress bar
        moves once per chunk.
    client : dask.distributed.Client, optional
        Run the chunks on its workers.
    progress : bool
        A tqdm progress bar on stderr, by scenarios finished (in-process and
        distributed runs; a lazy result is computed by dask, with dask's own
        diagnostics).
    rpm : like thrust, optional
        Deprecated: the shaft speed [rev/min]; pass ``shaft_speed=rpm/60`` instead.
    breakpoints, max_step : optional
        As for :func:`~fuzzyship.simulate.simulate`: the times [s] where a callable
        thrust jumps, and the longest integration step [s], so that no step crosses a
        jump or a pulse of it unseen.

    Returns
    -------
    MonteCarloResult
        Numpy arrays; dask arrays, with nothing computed yet, when any per-scenario
        input is a dask array (with ``client=`` too: compute it on the client's cluster).
        Results equal those of one ``simulate`` over all scenarios, bit for bit.

    Raises
    ------
    ParameterError
        Inputs of different lengths, an unknown ``params`` key, a value that is not
        finite, inverted, out of its domain or outside ``model.uncertainty``.

    Warns
    -----
    DomainWarning
        Once, for a run in which some bound left the range (``result.ok`` is False for
        those scenarios): when it returns, or for a lazy result when
        :meth:`MonteCarloResult.compute` computes it (not when its arrays are computed
        one by one, with ``dask.compute``: then check ``ok``).
    UserWarning
        For ``progress=True`` with a lazy result, which dask computes.
    """
    if outputs not in OUTPUTS:
        raise ParameterError(
            f"outputs must be 'summary' or 'final' for monte_carlo, got {outputs!r} (for "
            "every output time run fuzzyship.simulate on fewer scenarios)"
        )
    if chunk_size is None:
        chunk_size = CHUNK_SIZE
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) \
            or chunk_size < 1:
        raise ParameterError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    chunk_size = int(chunk_size)
    t = check_times(t)
    if u0 is None:
        raise ParameterError("u0 is required: one start speed [m/s] per scenario")
    u0 = _array("u0", u0)
    par = _params(params)
    shaft_speed = shaft_speed_argument(shaft_speed, rpm)
    kinds = {name: _drive(name, value, t) for name, value in (("thrust", thrust),
                                                              ("shaft_speed", shaft_speed))}
    sized = [("u0", u0)]
    sized += [(name, what) for name, (kind, what) in kinds.items() if kind == "slice"]
    sized += [(name, what.values) for name, (kind, what) in kinds.items() if kind == "shared"]
    for key, (low, high, point) in par.items():
        sized += [(f"params[{key!r}]", low)] if point else \
            [(f"params[{key!r}] low", low), (f"params[{key!r}] high", high)]
    n = _scenario_count(sized)
    if u0.ndim == 0:
        u0 = np.full(n, float(u0)) if not _is_dask(u0) else \
            _require("dask.array").full(n, u0, chunks=chunk_size)
    intervals = _intervals(model, par, n)
    inputs = {"u0": u0}
    for name, (kind, what) in kinds.items():
        if kind == "slice":
            inputs[name] = what
    for key, (low, high, point) in par.items():
        if point:
            inputs[key] = low if np.ndim(low) else np.full(n, float(low))
        else:
            inputs[f"{key}_low"] = low if np.ndim(low) else np.full(n, float(low))
            inputs[f"{key}_high"] = high if np.ndim(high) else np.full(n, float(high))
    lazy = any(_is_dask(x) for _, x in sized)
    if lazy:
        if progress:
            warnings.warn("progress=True shows nothing for a lazy result: dask computes it; "
                          "use dask's own diagnostics (dask.diagnostics.ProgressBar, or the "
                          "distributed dashboard)", UserWarning, stacklevel=2)
        return _lazy(model, t, outputs, n, chunk_size, u0, kinds, intervals, par, inputs,
                     breakpoints, max_step)
    # everything is in memory: check it all before the first chunk runs
    model.check_speed(u0, "u0")
    _check_values(model, par, 0)
    _check_structure(model, intervals, u0)
    bounds = [(a, min(a + chunk_size, n)) for a in range(0, n, chunk_size)]

    def args(a, b):
        return (a, n, u0[a:b], _at(*kinds["thrust"], a, b), _at(*kinds["shaft_speed"], a, b),
                {k: (_slice(lo, a, b), _slice(hi, a, b)) for k, (lo, hi) in intervals.items()},
                {k: (_slice(lo, a, b), _slice(hi, a, b), p) for k, (lo, hi, p) in par.items()},
                breakpoints, max_step)

    try:
        block = np.empty((_NROWS, n))
    except MemoryError:
        raise ParameterError(
            f"{n:,} scenarios need {RESULT_BYTES * n / 2**30:.3g} GiB for their results in "
            "memory, more than this machine has: run fewer at once, or give u0 as a "
            "dask array for a lazy result") from None
    reasons = []
    bar = _bar(progress, n)
    try:
        if client is None:
            for a, b in bounds:
                block[:, a:b], reason = _run_chunk(model, t, outputs, *args(a, b))
                reasons.append(reason)
                bar.update(b - a)
        else:
            reasons = _distributed(client, model, t, outputs, bounds, args, block, bar)
    finally:
        bar.close()
    result = _unpack(model, t, outputs, block, inputs, _joined_reasons(reasons))
    _warn_of_exits(result, stacklevel=3)
    return result


def _warn_of_exits(result: MonteCarloResult, stacklevel: int) -> None:
    """One DomainWarning for a computed run in which some bound left the range."""
    n = result.n
    if n and not np.all(result.ok):
        bad = int(np.count_nonzero(~result.ok))
        warnings.warn(
            f"in {bad} of {n} scenarios a bound left the speed range "
            f"{list(result.model.speed_range)} m/s, so their enclosure is not guaranteed "
            "(result.ok is False there; result.exits lists them)",
            DomainWarning, stacklevel=stacklevel)


def _distributed(client, model, t, outputs, bounds, args, block, bar) -> list[str]:
    """Run the chunks on ``client``'s workers into ``block``; return their rigour reasons
    in chunk order."""
    distributed = _require("distributed")
    if not isinstance(client, distributed.Client):
        raise ParameterError(f"client must be a dask.distributed.Client, got {client!r}")
    if client.status in ("closing", "closed"):
        raise ParameterError(f"client {client!r} is {client.status}: pass an open "
                             "dask.distributed.Client (or none, to run in this process)")
    # the model travels to every worker once; each chunk's task refers to it
    remote = client.scatter(model, broadcast=True, hash=False)
    futures = [client.submit(_run_chunk, remote, t, outputs, *args(a, b), pure=False)
               for a, b in bounds]
    where = {f.key: i for i, f in enumerate(futures)}
    reasons = [""] * len(bounds)
    try:
        for future in distributed.as_completed(futures):
            i = where[future.key]
            a, b = bounds[i]
            block[:, a:b], reasons[i] = future.result()
            bar.update(b - a)
    except BaseException:
        client.cancel(futures)
        raise
    return reasons


def _as_array(reason: str) -> np.ndarray:
    """A chunk's rigour reason as a one-element array, a block of a lazy result's."""
    return np.array([reason], dtype=object)


def _lazy(model, t, outputs, n, chunk_size, u0, kinds, intervals, par, inputs, breakpoints,
          max_step):
    dask = _require("dask")
    da = _require("dask.array")
    bounds = [(a, min(a + chunk_size, n)) for a in range(0, n, chunk_size)]

    def blocks(x):
        """One piece per chunk: a Delayed block of a dask array, a numpy slice, a number."""
        if _is_dask(x) and x.ndim == 1:
            return list(x.rechunk(chunk_size).to_delayed().ravel())
        return [_slice(x, a, b) for a, b in bounds]

    def drive(name):
        kind, what = kinds[name]
        if kind == "slice":
            return blocks(what)
        if kind == "shared":
            return [what.chunk(a, b) for a, b in bounds]
        # one copy in the graph, shared by every task
        shared = None if what is None else dask.delayed(what, pure=False, traverse=False)
        return [shared] * len(bounds)

    if not bounds:  # no scenarios: nothing to run (a dask array of length 0 has a chunk)
        return _unpack(model, t, outputs, da.zeros((_NROWS, 0)), inputs, "")
    remote = dask.delayed(model, pure=False, traverse=False)
    thrusts, shafts = drive("thrust"), drive("shaft_speed")
    ends = {k: (blocks(lo), blocks(hi)) for k, (lo, hi) in intervals.items()}
    own = {k: (blocks(lo), blocks(hi), p) for k, (lo, hi, p) in par.items()}
    run = dask.delayed(_run_chunk, pure=False)
    pieces = []
    reasons = []  # each chunk's rigour reason, computed with the arrays
    for i, (u0_i, (a, b)) in enumerate(zip(blocks(u0), bounds, strict=True)):
        task = run(remote, t, outputs, a, n, u0_i, thrusts[i], shafts[i],
                   {k: (lo[i], hi[i]) for k, (lo, hi) in ends.items()},
                   {k: (lo[i], hi[i], p) for k, (lo, hi, p) in own.items()},
                   breakpoints, max_step)
        pieces.append(da.from_delayed(task[0], shape=(_NROWS, b - a), dtype=float))
        # an array too, so that one optimisation of the arrays keeps the task shared
        reasons.append(da.from_delayed(dask.delayed(_as_array)(task[1]), shape=(1,),
                                       dtype=object))
    block = da.concatenate(pieces, axis=1) if pieces else da.zeros((_NROWS, 0))
    rigour = da.concatenate(reasons)
    return _unpack(model, t, outputs, block, inputs, rigour)


# -- drawing scenarios -------------------------------------------------------------------


def draw_scenarios(model, n: int, *, seed=None, u0=None, thrust=None,
                   shaft_speed=None) -> dict:
    """Random scenarios for :func:`monte_carlo`, as its keyword arguments.

    * ``u0``: uniform on the lower half of ``model.speed_range`` (or the given value);
    * ``thrust``: uniform on ``[0, R(0.9 hi)]`` [N], with ``R`` the model's exact
      resistance curve and ``hi`` the top of its speed range: steady speeds up to 90 %
      of the range (or the given value);
    * ``params``: each interval of ``model.uncertainty`` uniformly (none without one).
      The wake fraction and the thrust deduction
      (:data:`~fuzzyship.uncertainty.PROPELLER_KEYS`) act only
      on a propeller's thrust from a shaft speed: with the net thrust drawn here they
      have no effect (``fuzzyship montecarlo`` leaves them out), and with a
      ``shaft_speed`` instead each scenario is one member of them.
    * ``shaft_speed``, when given instead of a thrust: a constant shaft speed per
      scenario, uniform on ``(low, high)`` [rev/s] (or the given value), through the
      model's propeller.

    The draws come in that order and each is always made, so fixing one input, or
    drawing shaft speeds, leaves the others' draws as they were.

    Parameters
    ----------
    model : SurgeModel
    n : int
        Number of scenarios.
    seed : int or numpy.random.Generator, optional
    u0, thrust : float, optional
        Use this start speed [m/s] or thrust [N] for every scenario instead.
    shaft_speed : float or (float, float), optional
        A shaft speed [rev/s] for every scenario, or the interval ``(low, high)`` [rev/s]
        to draw each one from, instead of a thrust; needs ``model.propeller``, and at
        most its ``max_shaft_speed``.

    Returns
    -------
    dict
        ``u0`` ``(n,)``, ``thrust`` ``(n,)`` (or ``shaft_speed`` ``(n,)``) and ``params``
        (a dict of ``(n,)`` arrays).

    Raises
    ------
    ParameterError
        ``n`` is not a positive integer; ``shaft_speed`` is given with ``thrust``, without
        a propeller, not finite, ``low > high``, or beyond the propeller's
        ``max_shaft_speed``.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ParameterError(f"the number of scenarios must be a positive integer, got {n!r}")
    shaft = None if shaft_speed is None else _shaft_interval(model, shaft_speed, thrust)
    rng = np.random.default_rng(seed)
    lo, hi = model.speed_range
    # always drawn in this order, so that fixing one input leaves the others' draws as
    # they were
    start = rng.uniform(lo, 0.5 * (lo + hi), n)
    force = rng.uniform(0.0, float(model.curve(0.9 * hi)), n)
    if u0 is not None:
        start = np.full(n, float(model.check_speed(u0, "u0")))
    if thrust is not None:
        force = np.full(n, float(thrust))
    params = {}
    unc = model.uncertainty
    if unc is not None:
        for key in KEYS:
            iv = getattr(unc, key)
            if iv is not None:
                params[key] = rng.uniform(iv[0], iv[1], n)
    if shaft is None:
        return {"u0": start, "thrust": force, "params": params}
    return {"u0": start, "shaft_speed": rng.uniform(shaft[0], shaft[1], n), "params": params}


def _shaft_interval(model, shaft_speed, thrust) -> tuple[float, float]:
    """``(low, high)`` [rev/s] of :func:`draw_scenarios`' ``shaft_speed``, checked."""
    if thrust is not None:
        raise ParameterError("give thrust or shaft_speed, not both")
    prop = model.propeller
    if prop is None:
        raise ParameterError("shaft_speed needs a propeller: the model has none (a "
                             "config's propeller: section)")
    pair = np.atleast_1d(np.asarray(check_finite("shaft_speed", shaft_speed), dtype=float))
    if pair.shape not in ((1,), (2,)):
        raise ParameterError(f"shaft_speed must be one value or (low, high) [rev/s], got "
                             f"{shaft_speed!r}")
    low, high = float(pair[0]), float(pair[-1])
    if low > high:
        raise ParameterError(f"shaft_speed (low, high) must have low <= high, got "
                             f"({low!r}, {high!r}) rev/s")
    within_max_shaft_speed(np.array([low, high]), prop.max_shaft_speed, "shaft_speed =",
                           error=ParameterError)
    return low, high
