"""The ``fuzzyship`` console script.

Commands
--------
``fuzzyship simulate CONFIG``  run a manoeuvre set; print a summary, write CSV and PNG
``fuzzyship tune CONFIG -o OUT``  tune the memberships; write a tuned YAML
``fuzzyship check CONFIG``     validate a config; list its rules and bands
``fuzzyship paper``            reproduce the paper's tables and figures
``fuzzyship montecarlo CONFIG -o OUT``  many random scenarios: CSV and histograms
``fuzzyship fit RUN.csv ... --config CONFIG -o OUT``  resistance and mass from speed
trials; write the fitted YAML

Exit codes: 0 success, 1 a guarantee did not hold (a bound left the speed range),
2 bad input (config, arguments), 3 an unexpected internal error.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import re
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import __version__
from .errors import (
    DomainWarning,
    FuzzyshipError,
    ReferenceFailure,
    UnitsWarning,
    did_you_mean,
    exits_message,
)

EXIT_OK, EXIT_GUARANTEE, EXIT_INPUT, EXIT_INTERNAL = 0, 1, 2, 3


class Progress:
    """A minimal text progress bar on stderr (silent when stderr is not a terminal
    unless forced), so long work shows it is alive without another dependency."""

    def __init__(self, total: int, label: str, enabled: bool | None = None):
        self.total, self.label, self.count = max(total, 1), label, 0
        if enabled is None:
            isatty = getattr(sys.stderr, "isatty", None)
            enabled = bool(isatty and isatty())
        self.enabled = enabled

    def update(self, n: int = 1):
        """Count ``n`` more items done and redraw the bar."""
        self.count += n
        if self.enabled:
            done = min(30, int(30 * self.count / self.total))
            sys.stderr.write(f"\r{self.label} [{'#' * done}{'.' * (30 - done)}] "
                             f"{self.count}/{self.total}")
            sys.stderr.flush()

    def close(self, note: str = ""):
        """End the bar at the real count: work that stops early (a converged
        optimiser) shows a full bar with what was done, never a stalled ``3/20``."""
        if self.enabled and self.count:
            if self.count < self.total:
                sys.stderr.write(f"\r{self.label} [{'#' * 30}] done after {self.count} of "
                                 f"at most {self.total}" + (f" ({note})" if note else ""))
            sys.stderr.write("\n")
            sys.stderr.flush()


def _table(rows, headers) -> str:
    cells = [[str(h) for h in headers]] + [[str(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    lines = [fmt.format(*cells[0]), "  ".join("-" * w for w in widths)]
    lines += [fmt.format(*r) for r in cells[1:]]
    return "\n".join(lines)


# -- commands -------------------------------------------------------------------------


def _load(path):
    from .config import load

    return load(path)


def _count(n: int, word: str) -> str:
    """``'1 rule'``, ``'3 rules'``."""
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


#: Column-name tags of the speed units (``nominal_kn``), as :mod:`fuzzyship.records`
#: reads them back; force units are their own tag (``net_thrust_kN``).
_SPEED_TAG = {"m/s": "m_s", "knots": "kn", "knot": "kn", "kt": "kn", "kts": "kn", "kn": "kn",
              "km/h": "km_h", "mph": "mph"}
_SI_NAME = {"speed": "m/s", "force": "N", "mass": "kg"}


class _Units:
    """The file's units as shown on output: names and factors to SI, both from
    :data:`fuzzyship.config.UNITS` (the one table of conversions)."""

    def __init__(self, names):
        from .config import UNITS

        self.name = {q: names.get(q, next(iter(table))) for q, table in UNITS.items()}
        self.factor = {q: float(UNITS[q][n]) for q, n in self.name.items()}

    def spec(self, quantity: str) -> tuple[str, float]:
        """``(name, factor)``, as the plot functions take it."""
        return self.name[quantity], self.factor[quantity]

    def si(self, quantity: str) -> bool:
        return self.factor[quantity] == 1.0

    def tag(self, quantity: str) -> str:
        name = self.name[quantity]
        return _SPEED_TAG.get(name, name) if quantity == "speed" else name

    def value(self, quantity: str, si_value: float, fmt: str = ".6g") -> str:
        """``'8.262 kn (= 4.25 m/s)'``; ``'4.25 m/s'`` for an SI unit."""
        from .config import shown_in

        return shown_in(self.name, quantity, si_value, fmt)

    def cell(self, si_value: float, factor: float, fmt: str = ".6g") -> str:
        """A table cell in the file's unit with the SI value beside it."""
        if factor == 1.0:
            return f"{si_value:{fmt}}"
        return f"{si_value / factor:{fmt}} ({si_value:{fmt}})"

    def header(self, text: str, unit: str, si_unit: str, factor: float) -> str:
        """``'band [kn] (m/s)'``: the file's unit, and the SI unit of the bracketed value."""
        return f"{text} [{si_unit}]" if factor == 1.0 else f"{text} [{unit}] ({si_unit})"


def _slope_text(si_value: float, factor: float, unit: str) -> str:
    """``'0.3507 kN/knots (= 681.8 N s/m)'``, or ``'681.8 N s/m'`` in SI, as
    :meth:`_Units.value` writes other quantities."""
    if factor == 1.0:
        return f"{si_value:.4g} N s/m"
    return f"{si_value / factor:.4g} {unit} (= {si_value:.4g} N s/m)"


def _per_speed(force_unit: str, speed_unit: str, power: str) -> str:
    """A file's unit of force per speed to ``power``: ``kN/knots``, ``kN/(km/h)^2``."""
    speed = f"({speed_unit})" if "/" in speed_unit else speed_unit
    return f"{force_unit}/{speed}" if power == "1" else f"{force_unit}/{speed}^{power}"


def _law_lines(curve, units: _Units) -> list[str]:
    """The resistance law with its numbers in the file's units and in SI, so that a
    hand-converted coefficient can be checked."""
    from .curves import PolynomialResistance, PowerLaw, TabulatedResistance

    (sn, s), (fn, f) = units.spec("speed"), units.spec("force")
    si = s == 1.0 and f == 1.0

    def coefficient(c_si, power):
        c_file = c_si * s**power / f  # [force / speed^power] in the file's units
        si_unit = "N s/m" if power == 1 else f"N s^{power:g}/m^{power:g}"
        if si:
            return f"{c_si:.6g} {si_unit}"
        file_unit = _per_speed(fn, sn, f"{power:g}")
        return f"{c_file:.6g} {file_unit} (= {c_si:.6g} {si_unit})"

    if isinstance(curve, PowerLaw):
        return [f"resistance: power law R = c u|u|^(l-1): c = "
                f"{coefficient(curve.coefficient, curve.exponent)}, l = {curve.exponent:g}"]
    if isinstance(curve, PolynomialResistance):
        terms = ", ".join(f"c{k} = {coefficient(c, k)}"
                          for k, c in enumerate(curve.coefficients, 1))
        return [f"resistance: polynomial R = sum_k c_k u|u|^(k-1): {terms}"]
    if isinstance(curve, TabulatedResistance):
        return [f"resistance: table of {curve.speed.size} points, u from "
                f"{units.value('speed', float(curve.speed[0]), '.4g')} to "
                f"{units.value('speed', float(curve.speed[-1]), '.4g')}"]
    return [f"resistance: {type(curve).__name__}"
            + (" from hull particulars (docs/holtrop.md)"
               if type(curve).__name__ in ("HoltropMennen", "Ittc57") else "")]


def _operating_speeds(model):
    """25, 50 and 75 % of the top speed (of the range, far from rest) and their names."""
    lo, hi = model.speed_range
    speeds, shares = [], []
    for frac in (0.25, 0.5, 0.75):
        if lo <= frac * hi:
            speeds.append(frac * hi)
            shares.append(f"{frac:.0%} of top speed")
        else:  # a range far from rest: a share of the range instead
            speeds.append(lo + frac * (hi - lo))
            shares.append(f"{frac:.0%} of the range")
    return speeds, shares


def cmd_check(args) -> int:
    """``fuzzyship check``: validate a config and print its law, rules and bands."""
    from .membership import params_in_unit

    with warnings.catch_warnings():
        # check prints its questions itself, as notes after its headline
        warnings.simplefilter("ignore", UnitsWarning)
        loaded = _load(args.config)
    model = loaded.model
    units = _Units(loaded.units)
    (sn, s), (fn, f) = units.spec("speed"), units.spec("force")
    declared = ", ".join(f"{q} [{u}]" for q, u in loaded.units.items())
    questions = loaded.unit_questions
    asked = (f"; {_count(len(questions), 'question')} about its units, on stderr"
             if questions else "")
    print(f"{args.config}: OK{asked} - {model.name}, "
          f"{_count(len(model.regimes), 'regime')}, "
          f"{_count(len(model.rules), 'rule')} (file units: {declared})")
    for question in questions:
        print(f"note: {question}", file=sys.stderr)
    lo, hi = model.speed_range
    if units.si("speed"):
        range_text = f"[{lo:.6g}, {hi:.6g}] m/s"
    else:
        range_text = f"[{lo / s:.6g}, {hi / s:.6g}] {sn} (= [{lo:.6g}, {hi:.6g}] m/s)"
    print(f"total mass {units.value('mass', model.total_mass)}, speed range {range_text}, "
          f"tolerance {units.value('speed', model.tolerance, 'g')}")
    for line in _law_lines(model.curve, units):
        print(line)
    # what a simulation of this model can prove, before any input is chosen
    gaps = model.proof_gaps
    print("proof: the curve is certified and the memberships piecewise linear, so "
          "programmes, shaft speed and SpeedFeedback get proved bounds (docs/margin.md)"
          if not gaps else "proof: no result of this model is proved (result.rigorous is "
          "False): " + "; ".join(gaps))
    # R(u) at a few speeds, in both units: a coefficient converted by hand shows here
    speeds, shares = _operating_speeds(model)
    at = [*speeds, hi]
    force = model.curve(np.array(at))
    headers = ["R(u), the curve, at", units.header("R(u)", fn, "N", f)]
    print(_table([(f"u = {units.value('speed', u, '.4g')}", units.cell(r, f))
                  for u, r in zip(at, force, strict=True)], headers))

    def params(r, factor):
        shown = params_in_unit(r.membership.shape, r.membership.params, factor)
        return "[" + ", ".join(f"{p:.6g}" for p in shown) + "]"

    regime_rows, regime_heads = [], ["regime", "shape"]
    regime_heads += ([] if units.si("speed") else [f"params [{sn}]"]) + ["params [SI]", "rules"]
    for r in model.regimes:
        shown = [] if units.si("speed") else [params(r, s)]
        regime_rows.append((r.name, r.membership.shape, *shown, params(r, 1.0),
                            sum(1 for x in model.rules if x.regime == r.name)))
    print(_table(regime_rows, regime_heads))
    slope_factor = f / s  # [force/speed] of the file per N s/m
    slope_unit = f"{fn}/({sn})" if "/" in sn else f"{fn}/{sn}"

    def interval(r):
        a, b = r.interval
        text = f"[{a / s:.4g}, {b / s:.4g}]"
        return text if s == 1.0 else f"{text} ([{a:.4g}, {b:.4g}])"

    rows = [
        (i, r.regime, interval(r), units.cell(r.slope, slope_factor),
         units.cell(r.lower_intercept, f), units.cell(r.nominal_intercept, f),
         units.cell(r.upper_intercept, f), units.cell(r.speed_band, s, ".4g"))
        for i, r in enumerate(model.rules)
    ]
    print(_table(rows, [
        "rule", "regime", units.header("interval", sn, "m/s", s),
        units.header("slope", slope_unit, "N s/m", slope_factor),
        units.header("intercept of the lower line", fn, "N", f),
        units.header("intercept of the nominal line", fn, "N", f),
        units.header("intercept of the upper line", fn, "N", f),
        units.header("band", sn, "m/s", s)]))
    print("each rule's lines are R = slope u + intercept on its interval: the lower line "
          "lies below R(u), the upper line above it")
    print(f"worst rule band {units.value('speed', model.worst_band, '.4g')} (the largest "
          "(upper - lower)/slope of one rule)")
    # the steady a-priori band above a few operating speeds (docs/band.md)
    from .uncertainty import KEYS, QUANTITIES, Uncertainty

    unc = model.uncertainty
    if unc is not None:
        shown = []
        for name in KEYS:
            iv = getattr(unc, name)
            if iv is None:
                continue
            low, high = float(iv[0]), float(iv[1])
            q = QUANTITIES[name]
            if q is None:  # factors [-]
                shown.append(f"{name} [{low:.6g}, {high:.6g}]")
                continue
            # in the file's unit, with SI beside, as the rest of the report
            factor, unit = units.factor[q], units.name[q]
            text = f"{name} [{low / factor:.6g}, {high / factor:.6g}] {unit}"
            if factor != 1.0:
                text += f" (= [{low:.6g}, {high:.6g}] {_SI_NAME[q]})"
            shown.append(text)
        print("uncertainty: " + ", ".join(shown))
    alone = model.band_above(np.array(speeds), Uncertainty())
    headers = ["bounds staying at", "share", units.header("band, model", sn, "m/s", s)]
    columns = [alone]
    if unc is not None:
        headers.append(units.header("band, with the file's uncertainty", sn, "m/s", s))
        columns.append(model.band_above(np.array(speeds)))
    print("steady a-priori band u_upper - u_lower of bounds that stay at or above a speed, "
          "for a given thrust that does not grow with speed (docs/band.md):")
    print(_table([(f"u >= {units.value('speed', u, '.4g')}", share,
                   *(units.cell(c[i], s, ".4g") for c in columns))
                  for i, (u, share) in enumerate(zip(speeds, shares, strict=True))], headers))
    if unc is not None:
        print("the mass interval does not change a steady band; the wake fraction and the "
              "thrust deduction act only on a thrust from rpm, whose spread the band does not "
              "include")
    band = model.a_priori_band
    print(f"global a-priori band g/s = {units.value('speed', band, '.4g')}, model alone "
          f"(g = {units.value('force', model.force_gap, '.4g')} largest force gap "
          f"R_hi - R_lo, s = {_slope_text(model.contraction_rate, slope_factor, slope_unit)} "
          "smallest slope "
          "of the bounds, both over the whole range): it holds from any speed, but s is set "
          "where R is flattest, usually at rest; above rest the table is the figure to use")
    if loaded.tune:
        print("tunable: " + "; ".join(f"{s.regime} params {list(s.free)}" for s in loaded.tune))
    else:
        from .tune import default_free

        free = default_free(model)
        print("tunable (no tune: keys; the corners where neighbouring regimes overlap): "
              + ("; ".join(f"{x.regime} params {list(x.free)} within "
                           + ", ".join(f"[{a / s:.4g}, {b / s:.4g}]" for a, b in x.bounds)
                           + f" {sn}" for x in free) or "nothing"))
    if loaded.manoeuvres:
        print("manoeuvres: " + ", ".join(m.name for m in loaded.manoeuvres))
    return EXIT_OK


def _check_steps(steps):
    if steps < 2:
        raise FuzzyshipError(f"--steps must be >= 2, got {steps}")


def _check_output_folder(path: Path, force: bool, files: str):
    if path.exists() and not path.is_dir():
        raise FuzzyshipError(f"-o {path} is a file, not a folder")
    if path.exists() and not force:
        raise FuzzyshipError(f"output folder {path} exists; pass --force to overwrite its "
                             f"{files}")


@dataclass(frozen=True)
class _Run:
    """A manoeuvre as ``fuzzyship simulate`` runs it: a :class:`~fuzzyship.Programme`
    (so a repeated time is a true jump), a start speed and a duration, all SI."""

    name: str
    kind: str  # 'thrust' [N] or 'shaft_speed' [rev/s]: the simulate keyword
    programme: object
    u0: float
    duration: float

    @classmethod
    def of(cls, manoeuvre):
        _, given = manoeuvre.inputs(2)
        (kind, programme), = given.items()
        return cls(manoeuvre.name, kind, programme, manoeuvre.u0, manoeuvre.duration)

    def grid(self, steps: int) -> np.ndarray:
        """``steps`` uniform times over [0, duration] [s] plus every corner inside."""
        corners = [x for x in self.programme.times.tolist() if 0.0 < x < self.duration]
        return np.union1d(np.linspace(0.0, self.duration, int(steps)), corners)

    def drive(self, t, nominal, propeller):
        """``(net thrust [N], shaft speed [rev/s] or None)`` at ``t``: the programme, and
        for a shaft speed the net thrust of the propeller at the nominal speed."""
        values = np.asarray(self.programme(t), dtype=float).reshape(np.shape(t))
        if self.kind == "thrust":
            return values, None
        return np.asarray(propeller.net_thrust(nominal, values)), values


def _check_rpm(values, model, config) -> None:
    """Refuse ``--rpm`` values [rev/min] beyond the propeller's ``max_rpm`` (the model has
    a propeller), and note when all of them look like rev/s given for rpm."""
    top = model.propeller.max_shaft_speed
    # compared in rev/s, as the API does (rpm -> rev/s -> rpm need not round-trip)
    if top is not None and max(abs(v) / 60.0 for v in values) > top:
        worst = max(values, key=abs)
        raise FuzzyshipError(
            f"--rpm {worst:.10g} exceeds propeller.max_rpm = {top * 60.0:.10g} rpm of "
            f"{config}; give shaft speeds within +-{top * 60.0:.10g} rpm"
        )
    largest = max(abs(v) for v in values)
    if top is not None and 0.0 < largest <= top:
        # every value within max_shaft_speed in rev/s: rev/s given for rpm, likely
        print(f"note: --rpm is in rev/min: {largest:g} rpm is {largest / 60.0:.3g} rev/s; "
              f"a shaft speed of {largest:g} rev/s is --rpm {largest * 60.0:g}",
              file=sys.stderr)


def _command_line_run(args, units: _Units, model, default_duration: float) -> _Run:
    """The programme given by --thrust/--rpm, --times, --u0 and --duration, checked
    against ``model`` in the file's units (the API would say it in SI); without
    --duration it runs for ``default_duration`` [s], the longest manoeuvre's."""
    from .programme import Programme, rpm_as_shaft_speed

    if args.thrust is not None and args.rpm is not None:
        raise FuzzyshipError("give either --thrust or --rpm, not both")
    kind = "thrust" if args.thrust is not None else "rpm"
    values = args.thrust if kind == "thrust" else args.rpm
    times = args.times if args.times is not None else [0.0]
    if len(times) != len(values):
        raise FuzzyshipError(
            f"--times needs one time [s] per --{kind} value: got {len(times)} times for "
            f"{len(values)} values"
        )
    if kind == "rpm" and model.propeller is None:  # before anything the rpm would shape
        raise FuzzyshipError(f"--rpm needs a propeller: section in {args.config}; give "
                             "--thrust instead, or add a propeller")
    if args.duration is None:
        args.duration = default_duration
        print(f"note: no --duration: {default_duration:g} s, the longest of the "
              "manoeuvres simulate would otherwise run", file=sys.stderr)
    if not 0 < args.duration < math.inf:
        raise FuzzyshipError(f"--duration must be finite and > 0 [s], got {args.duration}")
    if not all(math.isfinite(x) for x in [*times, *values]):
        raise FuzzyshipError(f"--times and --{kind} must be finite numbers, got {times} and "
                             f"{values}")
    if times[-1] > args.duration:  # as a manoeuvre's times in a file
        raise FuzzyshipError(f"--times {times[-1]:g} s is after the end, --duration "
                             f"{args.duration:g} s; it would never act")
    if times[0] < 0:
        raise FuzzyshipError(f"--times must start at or after 0 s, got {times[0]}")
    if kind == "thrust":  # in the file's force unit, like the config's manoeuvres
        values = [v * units.factor["force"] for v in values]
    try:
        programme = Programme(times, values)
    except FuzzyshipError as exc:
        raise FuzzyshipError(f"--times/--{kind}: {exc}") from None
    if kind == "rpm":  # the Python API takes rev/s
        _check_rpm(values, model, args.config)
        kind, programme = "shaft_speed", rpm_as_shaft_speed(programme)
    start = 0.0 if args.u0 is None else args.u0
    if not math.isfinite(start):
        raise FuzzyshipError(f"--u0 must be a finite speed, got {start}")
    u0 = start * units.factor["speed"]
    lo, hi = model.speed_range
    if not lo <= u0 <= hi:
        name, factor = units.spec("speed")
        raise FuzzyshipError(
            f"--u0 {start:g} {name} is outside the speed_range [{lo / factor:.6g}, "
            f"{hi / factor:.6g}] {name} of {args.config}"
        )
    return _Run("command line", kind, programme, u0, args.duration)


def _valid_stats(res):
    """Statistics over the samples where both bounds hold (``res.valid``): worst band,
    worst |nominal - exact|, whether the exact speed is enclosed, and until when."""
    valid = np.asarray(res.valid, dtype=bool)
    exits = [e.time for e in res.exits if e.trajectory in ("lower", "upper")]
    until = min(exits) if exits else None
    if not valid[1:].any():  # the start alone, where every line is u0, shows nothing
        return None, None, None, until
    width = float(np.max(res.width[valid]))
    if res.reference is None:  # the exact reference failed (a warning said so)
        return width, None, None, until
    error = float(np.max(np.abs(res.nominal_error[valid])))
    ref = res.reference[valid]
    enclosed = bool(np.all((res.lower[valid] <= ref) & (ref <= res.upper[valid])))
    return width, error, enclosed, until


def cmd_simulate(args) -> int:
    """``fuzzyship simulate``: run manoeuvres or a programme; table, CSV and figure."""
    from .manoeuvres import standard_manoeuvres
    from .propulsion import rev_per_s_to_rpm

    _check_steps(args.steps)
    loaded = _load(args.config)
    model = loaded.model
    units = _Units(loaded.units)
    (sn, s), f = units.spec("speed"), units.factor["force"]
    runs = tuple(_Run.of(m) for m in (loaded.manoeuvres or standard_manoeuvres(model)))
    if args.thrust is not None or args.rpm is not None:
        runs = (_command_line_run(args, units, model, max(m.duration for m in runs)),)
    else:
        # they shape a programme given here; without one they would be ignored
        given = [name for name, value in (("--times", args.times), ("--u0", args.u0),
                                          ("--duration", args.duration)) if value is not None]
        if given:
            raise FuzzyshipError(
                f"{', '.join(given[:-1]) + ' and ' if len(given) > 1 else ''}{given[-1]} "
                f"{'shapes' if len(given) == 1 else 'shape'} a "
                "programme given with --thrust or --rpm; without one, simulate runs the "
                "file's manoeuvres, from their own start speeds and durations")
    if args.manoeuvre:
        names = [m.name for m in runs]
        unknown = [w for w in args.manoeuvre if w not in names]
        if unknown:
            raise FuzzyshipError(f"unknown manoeuvre(s) {unknown}; available: {names}")
        runs = tuple(m for m in runs if m.name in args.manoeuvre)
    if any(m.kind == "shaft_speed" for m in runs) and model.propeller is None:
        raise FuzzyshipError(f"an rpm programme needs a propeller: section in {args.config}")
    out = Path(args.output or Path(args.config).stem + "_simulation")
    _check_output_folder(out, args.force, "simulation.csv and simulation.png")
    results = []
    progress = Progress(len(runs), "simulating", enabled=args.progress)
    broken = False
    for m in runs:
        t = m.grid(args.steps)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", DomainWarning)
            try:
                res = model.simulate(t=t, u0=m.u0, reference=True, **{m.kind: m.programme})
            except ReferenceFailure as exc:
                # the bounds do not need the exact speed: report them without it
                print(f"warning: {m.name}: no exact speed, the bounds are reported without "
                      f"it: {exc.reason}", file=sys.stderr)
                res = model.simulate(t=t, u0=m.u0, **{m.kind: m.programme})
        for w in caught:
            if issubclass(w.category, DomainWarning):
                text = str(w.message)
                if res.exits and text == exits_message(res.exits, model.speed_range):
                    # the exits in the file's units; the API's pointers (result.exits,
                    # on_exit=) mean nothing here
                    text = exits_message(res.exits, model.speed_range, (sn, s),
                                         " (bounds_valid is 0 in the CSV from then on)")
                print(f"warning: {m.name}: {text}", file=sys.stderr)
        broken |= not res.ok
        thrust, shaft = m.drive(res.t, res.nominal, model.propeller)
        results.append((m, res, thrust, shaft))
        progress.update()
    progress.close()

    # the files first, so that a closed stdout (`| head`) cannot lose them
    out.mkdir(parents=True, exist_ok=True)
    csv = out / "simulation.csv"
    tag, ftag = units.tag("speed"), units.tag("force")
    with csv.open("w", encoding="utf-8") as fh:
        # speeds in the file's speed unit, thrust in its force unit; rpm is empty for a
        # thrust programme; bounds_valid is 0 from the first time a bound left the speed
        # range on: the bounds after it are not guaranteed
        fh.write(f"manoeuvre,t_s,nominal_{tag},lower_{tag},upper_{tag},exact_{tag},"
                 f"a_priori_band_{tag},net_thrust_{ftag},rpm,bounds_valid\n")
        for m, res, thrust, shaft in results:
            name = '"' + m.name.replace('"', '""') + '"' if "," in m.name else m.name
            speeds = (res.nominal / s, res.lower / s, res.upper / s,
                      None if res.reference is None else res.reference / s, res.band / s)
            # the file gives shaft speeds in rev/min, as the config does
            shafts = rev_per_s_to_rpm(shaft) if shaft is not None else [None] * res.t.size
            for k, ok in enumerate(res.valid):
                cells = [f"{res.t[k]:.10g}",
                         *("" if x is None else f"{x[k]:.10g}" for x in speeds),
                         f"{thrust[k] / f:.10g}",
                         "" if shafts[k] is None else f"{shafts[k]:.10g}", f"{int(ok)}"]
                fh.write(name + "," + ",".join(cells) + "\n")
    written = [csv]
    try:
        from .plot import save_simulation_figure
    except ImportError as exc:  # plotting is optional: the numbers are what matter
        print(f"warning: no figure written ({exc})", file=sys.stderr)
    else:
        png = out / "simulation.png"
        save_simulation_figure(
            [(m.name, res) for m, res, _, _ in results], png, speed_unit=units.spec("speed"),
            force_unit=units.spec("force"),
            inputs=[{"thrust": thrust, "shaft_speed": shaft} for _, _, thrust, shaft in results])
        written.append(png)
    rows = []
    for m, res, _, _ in results:
        width, error, enclosed, until = _valid_stats(res)
        times = res.regime_time()
        rows.append((
            m.name,
            "-" if width is None else f"{width / s:.4g}",
            "-" if error is None else f"{error / s:.4g}",
            # over the samples where both bounds hold; "bounds hold" says until when
            "-" if width is None or enclosed is None else "yes" if enclosed else "NO",
            "throughout" if until is None else f"until t = {until:.4g} s",
            "yes" if np.all(res.rigorous) else "no",
            ", ".join(f"{k} {v:.4g}" for k, v in times.items()),
        ))
    lo, hi = model.speed_range
    half = lo + 0.5 * (hi - lo)
    print(f"{model.name}: {_count(len(model.rules), 'rule')}, worst rule band "
          f"{units.value('speed', model.worst_band, '.4g')}, a-priori band above "
          f"{units.value('speed', half, '.4g')} "
          f"{units.value('speed', model.band_above(half, {}), '.4g')} "
          + ("for the model alone, without the file's uncertainty "
             if model.uncertainty is not None and not model.uncertainty.empty else "")
          + "(fuzzyship check lists more)")
    print(_table(rows, ["manoeuvre", f"worst band [{sn}]", f"worst |nominal - exact| [{sn}]",
                        "enclosed", "bounds hold", "proved", "time in regime [s]"]))
    # why a result is not proved (result.rigour): each reason once, with its manoeuvres
    reasons: dict[str, list[str]] = {}
    for m, res, _, _ in results:
        if not np.all(res.rigorous):
            reasons.setdefault(res.rigour, []).append(m.name)
    for reason, names in reasons.items():
        print(f"not proved for {', '.join(names)}: {reason} (README, 'How the guarantee "
              "works, and where it stops')")
    if broken:
        empty = any(row[1] == "-" for row in rows)
        print("a bound left the speed range: the worst band and error are taken only over "
              "the samples before it (bounds_valid = 1 in the CSV)"
              + ("; '-' where no sample after the start had both bounds in the range"
                 if empty else ""))
    print("wrote " + " and ".join(str(p) for p in written))
    return EXIT_GUARANTEE if broken else EXIT_OK


def cmd_tune(args) -> int:
    """``fuzzyship tune``: tune the memberships and write the file with comments kept."""
    from .config import write_tuned
    from .tune import tune

    _check_steps(args.steps)
    output = Path(args.output)
    if output.resolve() == Path(args.config).resolve():
        raise FuzzyshipError(f"-o {args.output} is the input file; write the tuned config "
                             "elsewhere and compare before replacing it")
    _check_output_file("-o", output, args.force)
    for flag, value in (("--maxiter", args.maxiter), ("--max-evaluations", args.max_evaluations)):
        if value is not None and value < 1:
            raise FuzzyshipError(f"{flag} must be an integer >= 1, got {value}")
    if not 0.0 <= args.min_gain < 1.0:
        raise FuzzyshipError(f"--min-gain must be a fraction in [0, 1), got {args.min_gain}")
    if not 0.0 <= args.round_rtol < 1.0:
        raise FuzzyshipError(f"--round-rtol must be a fraction in [0, 1), got "
                             f"{args.round_rtol}")
    loaded = _load(args.config)
    units = _Units(loaded.units)
    progress = Progress(args.maxiter, "tuning", enabled=args.progress)
    note = ""
    try:
        tuned, report = tune(
            loaded.model, args.objective, free=list(loaded.tune) or None,
            tune_nodes=args.nodes, manoeuvres=loaded.manoeuvres or None, steps=args.steps,
            maxiter=args.maxiter, max_evaluations=args.max_evaluations,
            callback=lambda *_: progress.update(), min_gain=args.min_gain,
            round_rtol=None if args.no_round else args.round_rtol,
            round_speed_unit=units.factor["speed"])
        note = report.message
    finally:
        progress.close(note)
    print(report.summary(speed_unit=units.spec("speed"), force_unit=units.spec("force")))
    if not report.helpful and not args.force:
        print(f"nothing written to {output}: tuning cannot help (see the verdict); pass "
              "--force to write the tuned config anyway")
        return EXIT_OK
    write_tuned(args.config, output, tuned)
    print(f"wrote {output}")
    return EXIT_OK


def cmd_paper(args) -> int:
    """``fuzzyship paper``: print the paper's tables and save its figures."""
    from . import paper

    out = Path(args.output)
    _check_output_folder(out, args.force, "fig_1_1.png and fig_2_1.png")
    text = paper.report(args.variant)
    written = []
    try:
        from .plot import paper_figures, save_figure
    except ImportError as exc:  # the tables are the main job
        print(f"warning: no figures written ({exc})", file=sys.stderr)
    else:
        out.mkdir(parents=True, exist_ok=True)
        written = [save_figure(fig, out / f"{name}.png")
                   for name, fig in paper_figures().items()]
    print(text)
    for p in written:
        print(f"wrote {p}")
    return EXIT_OK


#: The quantity of each Monte Carlo column that carries one, by the column's name
#: (:meth:`fuzzyship.montecarlo.MonteCarloResult.table`; parameters without a suffix).
_SI_SUFFIX = {"speed": "_m_s", "force": "_N", "mass": "_kg"}


def _in_file_units(cols: dict, units: _Units) -> dict:
    """The Monte Carlo table with its speeds, forces and masses in the file's units, the
    unit in each converted column's name (``u0_kn``, ``thrust_kN``, ``mass_tonnes``); an
    SI file's columns are returned as they are."""
    out = {}
    for name, value in cols.items():
        quantity, base = None, name
        for q, suffix in _SI_SUFFIX.items():
            if name.endswith(suffix):
                quantity, base = q, name[: -len(suffix)]
        if quantity is None or units.si(quantity):
            out[name] = value
            continue
        value = np.asarray(value, dtype=float) / units.factor[quantity]
        out[f"{base}_{units.tag(quantity)}"] = value
    return out


def _warm_up_sizes(n: int, chunk: int) -> tuple[int, ...]:
    """Scenarios of the warm-up runs for ``n`` scenarios in chunks of ``chunk``: one run
    per kernel the chunks take, :data:`~fuzzyship.engine.PARALLEL_BATCH_MIN` for the
    parallel one (a chunk of at least that many) and 1 for the serial one (a smaller
    chunk, the last one included)."""
    from .engine import PARALLEL_BATCH_MIN

    sizes = {min(chunk, n)} | ({n % chunk} if n % chunk else set())
    return tuple(sorted({PARALLEL_BATCH_MIN if size >= PARALLEL_BATCH_MIN else 1
                         for size in sizes}, reverse=True))


def _warm_up(monte_carlo, model, drawn: dict, sizes, duration: float) -> float:
    """Seconds [s] to run the first ``k`` drawn scenarios over ``duration`` [s], for each
    ``k`` in ``sizes`` (:func:`_warm_up_sizes`): each compiles (or loads from numba's
    cache) a kernel the run takes, so that the run's own time leaves it out."""
    tic = time.perf_counter()
    for k in sizes:
        few = {key: ({name: v[:k] for name, v in value.items()} if key == "params"
                     else value[:k]) for key, value in drawn.items()}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DomainWarning)
            monte_carlo(model, np.array([0.0, duration]), **few, outputs="summary",
                        chunk_size=k, progress=False)
    return time.perf_counter() - tic


def _scenarios_exceed_memory(scenarios: int) -> str:
    return (f"--scenarios {scenarios:,} needs more memory than this machine has for their "
            "inputs, results and CSV; run fewer, in several runs with different --seed")


def cmd_montecarlo(args) -> int:
    """``fuzzyship montecarlo``: many members of an uncertain family, with a summary."""
    from .montecarlo import SCALE_EXTRA, draw_scenarios, monte_carlo
    from .propulsion import rev_per_s_to_rpm, rpm_to_rev_per_s
    from .uncertainty import PROPELLER_KEYS

    for name, value in (("--scenarios", args.scenarios), ("--chunk-size", args.chunk_size)):
        if value < 1:
            raise FuzzyshipError(f"{name} must be >= 1, got {value}")
    if not 0 < args.duration < math.inf:
        raise FuzzyshipError(f"--duration must be finite and > 0 [s], got {args.duration}")
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise FuzzyshipError(f"-o {out} is a file, not a folder")
    if out.exists() and not args.force:
        raise FuzzyshipError(f"output folder {out} exists; pass --force to overwrite its "
                             "montecarlo.csv and montecarlo.png")
    loaded = _load(args.config)
    model = loaded.model
    units = _Units(loaded.units)
    speed_unit, s = units.spec("speed")
    u0 = None
    if args.u0 is not None:
        if not math.isfinite(args.u0):
            raise FuzzyshipError(f"--u0 must be a finite speed, got {args.u0}")
        u0 = args.u0 * s
        lo, hi = model.speed_range
        if not lo <= u0 <= hi:  # said in the unit it was given in
            raise FuzzyshipError(f"--u0 {args.u0:g} {speed_unit} is outside the model's "
                                 f"speed_range [{lo / s:g}, {hi / s:g}] {speed_unit}")
    shaft = None
    if args.rpm is not None:
        if model.propeller is None:
            raise FuzzyshipError(f"--rpm needs a propeller: section in {args.config}; "
                                 "without it the scenarios draw a net thrust")
        if len(args.rpm) > 2 or not all(math.isfinite(v) for v in args.rpm) \
                or args.rpm[0] > args.rpm[-1]:
            raise FuzzyshipError("--rpm takes one shaft speed, or LOW HIGH with LOW <= HIGH "
                                 f"[rev/min], finite; got {' '.join(map(str, args.rpm))}")
        _check_rpm(args.rpm, model, args.config)
        shaft = tuple(rpm_to_rev_per_s(v) for v in args.rpm)
    try:
        drawn = draw_scenarios(model, args.scenarios, seed=args.seed, u0=u0, shaft_speed=shaft)
    except MemoryError:
        raise FuzzyshipError(_scenarios_exceed_memory(args.scenarios)) from None
    # with a net thrust drawn, a propeller's intervals change nothing; with --rpm each
    # scenario is one member of them
    idle = [] if shaft is not None else \
        [key for key in PROPELLER_KEYS if drawn["params"].pop(key, None) is not None]
    t = np.array([0.0, args.duration])
    progress = args.progress
    if progress is None:
        isatty = getattr(sys.stderr, "isatty", None)
        progress = bool(isatty and isatty())
    client = None
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise FuzzyshipError(f"--scheduler needs dask.distributed: {SCALE_EXTRA}") from None
        try:
            client = Client(args.scheduler, timeout="20s")
        except (OSError, ValueError) as exc:
            raise FuzzyshipError(f"cannot reach the dask scheduler at {args.scheduler!r}: "
                                 f"{exc}") from None
    warmup, cold = 0.0, False
    if client is None:
        # a few scenarios first, over a short time: the engine compiles (or loads from
        # numba's cache) once, so that the rate printed is the run's own
        from .engine import PARALLEL_BATCH_MIN

        sizes = _warm_up_sizes(args.scenarios, args.chunk_size)
        cold = _engine_is_cold(True, parallel=PARALLEL_BATCH_MIN in sizes)
        warmup = _warm_up(monte_carlo, model, drawn, sizes, min(args.duration, 1.0))
    tic = time.perf_counter()
    try:
        with warnings.catch_warnings():
            # counted below from result.ok instead of one warning per run
            warnings.simplefilter("ignore", DomainWarning)
            res = monte_carlo(model, t, **drawn, outputs="summary", chunk_size=args.chunk_size,
                              client=client, progress=progress)
    except MemoryError:  # the CSV's table, say: the library refuses its own arrays
        raise FuzzyshipError(_scenarios_exceed_memory(args.scenarios)) from None
    finally:
        if client is not None:
            client.close()
    seconds = time.perf_counter() - tic

    # the files first, so that a closed stdout (`| head`) cannot lose them
    out.mkdir(parents=True, exist_ok=True)
    csv = out / "montecarlo.csv"
    cols = _in_file_units(res.table(), units)
    if "shaft_speed_rev_s" in cols:  # in the unit --rpm took, as simulate's CSV has it
        cols = {("rpm" if k == "shaft_speed_rev_s" else k):
                (rev_per_s_to_rpm(np.asarray(v, dtype=float)) if k == "shaft_speed_rev_s" else v)
                for k, v in cols.items()}
    fmt = ["%d" if k in ("scenario", "ok", "rigorous") else "%.10g" for k in cols]
    data = np.column_stack([np.asarray(v, dtype=float) for v in cols.values()])
    np.savetxt(csv, data, fmt=fmt, delimiter=",", header=",".join(cols), comments="")
    written = [csv]
    bad = int(np.count_nonzero(~res.ok))
    try:
        from .plot import save_montecarlo_figure
    except ImportError as exc:  # plotting is optional: the numbers are what matter
        print(f"warning: no figure written ({exc})", file=sys.stderr)
    else:
        # the figure shows what the statistics count: the scenarios whose bounds held
        written.append(save_montecarlo_figure(res, out / "montecarlo.png",
                                              speed_unit=units.spec("speed"),
                                              ok_only=bad > 0))
    where = f"on {args.scheduler}" if args.scheduler else "in this process"
    compiled = (f", after {warmup:.1f} s compiling the engine (once per installation)"
                if cold else "")
    print(f"{model.name}: {res.n:,} scenarios over {args.duration:g} s in {seconds:.2f} s "
          f"{where} ({res.n / seconds:,.0f} scenarios/s){compiled}, seed {args.seed}")
    if idle:
        print(f"note: the {' and '.join(k.replace('_', ' ') for k in idle)} interval"
              f"{'s act' if len(idle) > 1 else ' acts'} only on a thrust from a shaft speed; "
              f"the input here is the net thrust, so {'they are' if len(idle) > 1 else 'it is'}"
              " not sampled; --rpm LOW HIGH samples shaft speeds and them")
    # the statistics of the scenarios whose enclosure holds: a bound that left the range
    # is held at its end with the others, a narrow band that bounds nothing
    good = res.ok
    if np.any(good):
        rows = [(name, *(f"{q / s:.4f}" for q in
                         np.quantile(line[good], [0.0, 0.05, 0.5, 0.95, 1.0])))
                for name, line in zip(("nominal", "lower", "upper"), res.final, strict=True)]
        over = (f" (over the {int(np.count_nonzero(good)):,} scenarios whose bounds stayed "
                "in the range)") if bad else ""
        print(_table(rows, [f"final speed [{speed_unit}]{over}", "min", "5 %", "median",
                            "95 %", "max"]))
        widest = float(np.max((res.final.upper - res.final.lower)[good]))
        print(f"widest final band {widest / s:.4g} {speed_unit}; "
              f"{bad:,} scenarios whose bounds left the speed range")
    else:
        print("every scenario's bounds left the speed range: no statistics (the CSV has "
              "them, with ok = 0)")
    if not np.all(res.rigorous):
        unproved = int(np.count_nonzero(~res.rigorous))
        print(f"note: the bounds' numerical margin is an estimate, not proved, in "
              f"{unproved:,} scenarios: {res.rigour}")
    unc = model.uncertainty
    if unc is not None and unc.current is not None:
        lo, hi = model.speed_range
        print(f"speeds are over the ground: the speed range [{lo / s:.4g}, {hi / s:.4g}] "
              f"{speed_unit} holds the speed through the water u - u_c, so under a current "
              "a speed may lie outside it and its bounds still hold")
    print("wrote " + " and ".join(str(p) for p in written))
    return EXIT_GUARANTEE if bad else EXIT_OK


# -- fit -------------------------------------------------------------------------------


def _parameter_unit(name: str, law: str, units: _Units | None = None) -> str:
    """A fitted parameter's unit, for the table's brackets: SI, or the file's."""
    si = units is None or (units.si("speed") and units.si("force"))
    sn = "m/s" if units is None else units.name["speed"]

    def per(power: str) -> str:  # force per speed to a power
        if si:
            return "N s/m" if power == "1" else (
                "N (s/m)^l" if power == "l" else f"N s^{power}/m^{power}")
        return _per_speed(units.name["force"], sn, power)

    if name == "coefficient":
        return per("2" if law == "quadratic" else "l")
    if name == "exponent":
        return "-"
    if name == "mass":
        return "kg" if units is None else units.name["mass"]
    if name.startswith("u0["):
        return sn
    return per(name[1:])  # c1 ... cK of a polynomial


def _in_units(fit, name: str, units: _Units) -> tuple[float, float]:
    """``(value, standard error)`` of a fitted parameter in the file's units."""
    from .fit import parameter_in_units

    return parameter_in_units(fit, name, *(units.factor[q] for q in ("speed", "force",
                                                                     "mass")))


def _fit_rows(fit, labels, units: _Units):
    """Rows of the parameter table, in the file's units: name [unit], value, standard
    error, interval (value +- the SI interval's quantile times the error)."""
    rows = []
    for name in fit.parameter_names:
        shown = name
        if name.startswith("u0["):
            shown = f"u0 {labels[int(name[3:-1])]}"
        elif name == "mass":
            shown = "mass (total, added mass incl.)"
        value, se = _in_units(fit, name, units)
        low, high = fit.confidence_intervals[name]
        si_se = fit.standard_errors[name]
        if math.isfinite(si_se) and si_se > 0:
            q = (high - low) / (2.0 * si_se)
            low, high = value - q * se, value + q * se
        rows.append((f"{shown} [{_parameter_unit(name, fit.law, units)}]", f"{value:.6g}",
                     f"{se:.3g}", f"[{low:.6g}, {high:.6g}]"))
    return rows


def _check_output_file(option: str, path: Path, force: bool):
    if path.is_dir():
        raise FuzzyshipError(f"{option} {path} is a folder; give a file name")
    if path.exists() and not force:
        raise FuzzyshipError(f"{option} {path} exists; pass --force to overwrite it")
    if not path.parent.is_dir():
        raise FuzzyshipError(f"{option} {path}: the folder {path.parent} does not exist")


#: A fitted mass this many times the file's, or less, is noted: a plausible correction
#: within it, a units slip in a column's name (knots as m/s) more likely beyond.
_MASS_NOTE = 1.5


def _check_fitted_mass(fitted: float, model, units) -> None:
    """Refuse a fitted total mass [kg] beyond ``MASS_SLIP`` times the file's, a unit slip
    in the runs' columns, before anything is written."""
    from .uncertainty import MASS_SLIP

    ratio = fitted / model.total_mass
    if not 1.0 / MASS_SLIP <= ratio <= MASS_SLIP:
        raise FuzzyshipError(
            f"the fitted total mass {units.value('mass', fitted)} is {ratio:.3g} times the "
            f"file's {units.value('mass', model.total_mass)} (mass + added_mass), nothing "
            "was written: check the units in the runs' column names (u_m/s, u_knots, "
            "thrust_N, thrust_kN, ...); if the file's mass is a placeholder, correct it "
            "there")


def _given_mass(value, model, units) -> float:
    """``fit --mass`` in the file's mass unit, as total mass [kg], checked against the
    file's total mass: a mass a thousand times too light made the fit's ODE so stiff
    that it ran for many minutes, without a word."""
    from .uncertainty import MASS_SLIP

    given = value * units.factor["mass"]
    ratio = given / model.total_mass
    if not 1.0 / MASS_SLIP <= ratio <= MASS_SLIP:
        raise FuzzyshipError(
            f"--mass {value:g} {units.name['mass']} is {ratio:.3g} times the file's total "
            f"mass {units.value('mass', model.total_mass)} (mass + added_mass): check its "
            f"units (--mass is in the file's mass unit, {units.name['mass']}); if the "
            "file's mass is a placeholder, correct it there")
    return given


#: The share [-] of the model's speed range beyond the trials' speeds above which
#: ``fuzzyship fit`` notes the extrapolation.
EXTRAPOLATION_NOTE = 0.05


def _note_extrapolation(fit, model, units: _Units) -> None:
    """Note where the config's speed range reaches beyond the recorded speeds: there the
    fitted curve is extrapolated, and the model's bounds are the extrapolation's."""
    low, high = fit.speed_span
    lo, hi = model.speed_range
    beyond = [(a, b) for a, b in ((lo, min(low, hi)), (max(high, lo), hi))
              if b - a > EXTRAPOLATION_NOTE * (hi - lo)]
    if beyond:
        parts = " and ".join(f"{units.value('speed', a)} to {units.value('speed', b)}"
                             for a, b in beyond)
        print(f"note: the runs recorded speeds from {units.value('speed', low)} to "
              f"{units.value('speed', high)}; from {parts} of the speed range the fitted "
              "curve is extrapolated, and the model's bounds hold for that curve, not "
              "for the ship (add runs there, or narrow speed_range)", file=sys.stderr)
    try:
        family = fit.uncertainty()
    except FuzzyshipError as exc:
        print(f"note: the model's bounds are those of the fitted curve and mass; the fit's "
              f"region gives no family ({exc})", file=sys.stderr)
        return
    pairs = [("resistance_factor", family.resistance_factor, 1.0)]
    if family.mass is not None:
        pairs.append(("mass", family.mass, units.spec("mass")[1]))
    items = ", ".join(f"{key}: [{_rounded(float(lo) / scale, -1)}, "
                      f"{_rounded(float(hi) / scale, 1)}]" for key, (lo, hi), scale in pairs)
    level = f"{fit.confidence:.0%}".replace("%", " %")
    print(f"note: the model's bounds are those of the fitted curve and mass. For bounds on "
          f"every ship the fit's {level} region allows (docs/fit.md, 'From a fit to bounds "
          f"on the ship'), add to the config, in its mass unit: uncertainty: {{{items}}}",
          file=sys.stderr)


def _rounded(value: float, direction: int, digits: int = 7) -> str:
    """``value`` to ``digits`` significant digits, rounded down (``direction`` -1) or up
    (+1), so that an interval written from it holds the one computed."""
    import decimal

    exact = decimal.Decimal(value)
    if exact == 0:
        return "0"
    quantum = decimal.Decimal(1).scaleb(exact.adjusted() - digits + 1)
    mode = decimal.ROUND_FLOOR if direction < 0 else decimal.ROUND_CEILING
    return f"{float(exact.quantize(quantum, rounding=mode)):.{digits}g}"


def cmd_fit(args) -> int:
    """``fuzzyship fit``: fit resistance and mass to trial records; write the config."""
    from .fit import LAWS, MAX_NFEV, fit_trial
    from .records import read_trials

    # the arguments first, so that a typo costs no fit
    if args.law not in LAWS:
        raise FuzzyshipError(f"--law: unknown law {args.law!r}{did_you_mean(args.law, LAWS)}; "
                             f"allowed: {', '.join(LAWS)}")
    if args.law == "polynomial" and (args.degree is None or args.degree < 1):
        raise FuzzyshipError(f"--law polynomial needs --degree K, an integer >= 1 (3 for "
                             f"linear, quadratic and cubic damping), got {args.degree}")
    if args.law != "polynomial" and args.degree is not None:
        raise FuzzyshipError(f"--degree is only for --law polynomial, got --degree "
                             f"{args.degree} with --law {args.law}")
    if args.mass is not None and not 0 < args.mass < math.inf:
        raise FuzzyshipError(f"--mass must be finite and > 0 (in the file's mass unit), got "
                             f"{args.mass}")
    if args.noise is not None and not 0 < args.noise < math.inf:
        raise FuzzyshipError(f"--noise must be finite and > 0 (in the config's speed unit), "
                             f"got {args.noise}")
    output = Path(args.output)
    _check_output_file("-o", output, args.force)
    figure = None
    if args.plot is not None:
        figure = Path(args.plot)
        _check_output_file("--plot", figure, args.force)
        if figure.resolve() == output.resolve():
            raise FuzzyshipError(f"--plot {figure} is also the -o file")
        try:
            from .plot import save_trial_fit_figure
        except ImportError as exc:
            raise FuzzyshipError(f"--plot needs matplotlib ({exc})") from None
    loaded = _load(args.config)
    model = loaded.model
    units = _Units(loaded.units)
    sn, s = units.spec("speed")
    mass = None if args.mass is None else _given_mass(args.mass, model, units)
    # a bare column (u, thrust) beside a file in other units is refused, not guessed:
    # runs logged in knots as u were read as m/s, and the fit wrote the ship in the
    # wrong units as a success
    named = {column: units.name[q] for column, q in (("u", "speed"), ("thrust", "force"))
             if not units.si(q)}
    runs = read_trials(args.runs, named=named)
    if model.propeller is None:
        with_rpm = [r.name for r in runs if r.uses_propeller]
        if with_rpm:
            raise FuzzyshipError(
                f"{with_rpm[0]} records rpm, but {args.config} has no propeller: section to "
                "turn it into thrust; add the propeller, or record thrust instead")
    labels = [Path(r.name).name for r in runs]
    progress = Progress(MAX_NFEV, "fitting", enabled=args.progress)
    try:
        fit = fit_trial(runs, propeller=model.propeller, law=args.law, degree=args.degree,
                        mass=mass, u0="fit", callback=progress.update,
                        noise=None if args.noise is None else args.noise * s)
    except FuzzyshipError as exc:  # name the files: the fit sees only runs
        raise FuzzyshipError(f"fitting {', '.join(labels)}: {exc}") from None
    finally:
        progress.close()

    unc = model.uncertainty
    if fit.success and mass is None and unc is not None and unc.mass is not None:
        # the interval replaces the mass wherever it applies: the fitted one is unused
        low, high = (float(np.min(unc.mass[0])), float(np.max(unc.mass[1])))
        where = "inside" if low <= fit.mass <= high else "outside"
        print(f"note: {args.config} has an uncertainty mass interval "
              f"[{units.value('mass', low)}, {units.value('mass', high)}], which replaces "
              f"the mass in its simulations; the fitted total mass "
              f"{units.value('mass', fit.mass)} is {where} it, and the interval is written "
              "unchanged: update it by hand", file=sys.stderr)
    if fit.success and mass is None:
        _check_fitted_mass(fit.mass, model, units)
        ratio = fit.mass / model.total_mass
        if not 1.0 / _MASS_NOTE <= ratio <= _MASS_NOTE:  # knots as m/s gave 1.99
            print(f"note: the fitted total mass is {ratio:.3g} times the file's: check the "
                  "units in the runs' column names (knots as m/s makes about 2)",
                  file=sys.stderr)
    if fit.success:
        _note_extrapolation(fit, model, units)
    # the files first, so that a closed stdout (`| head`) cannot lose them
    written = []
    if fit.success:
        from .config import write_fitted

        written.append(write_fitted(args.config, output, fit))
        if figure is not None:
            written.append(save_trial_fit_figure(fit, figure, speed_unit=units.spec("speed"),
                                                 mass_unit=units.spec("mass")))
    level = f"{fit.confidence:.0%}".replace("%", " %")
    mass_note = "given (--mass)" if args.mass is not None else "fitted"
    print(f"{args.config}: {fit.law} law fitted to {len(runs)} run(s), "
          f"{sum(r.time.size for r in runs)} samples, mass {mass_note}, initial speeds fitted "
          "(in the file's units, as the YAML is written)")
    print(_table(_fit_rows(fit, labels, units),
                 ["parameter [unit]", "value", "standard error", f"{level} interval"]))
    print(_table([(label, r.time.size, f"[{r.time[0]:g}, {r.time[-1]:g}]",
                   "rpm" if r.uses_propeller else "thrust", f"{rms / s:.4g}")
                  for label, r, rms in zip(labels, runs, fit.run_residuals, strict=True)],
                 ["run", "samples", "time [s]", "input", f"RMS residual [{sn}]"]))
    if not fit.success:
        advice = ("check --mass" if args.mass is not None else "give --mass")
        si = "" if units.si("speed") and units.si("force") and units.si("mass") else (
            " (the message's numbers are in SI: m/s, N, kg)")
        message = fit.message
        if fit.misfit and not fit.noise_given:  # the library's advice, in this command's terms
            message += " (--noise, in the config's speed unit)"
        raise FuzzyshipError(f"the fit did not succeed ({message}){si}; nothing was "
                             f"written. Check the units in the runs' column names, add runs "
                             f"that cross the speed range, or {advice}")
    rigid = fit.mass - model.added_mass
    si_note = "" if units.si("speed") or not fit.noise_given else (
        " (the message's speeds are in m/s)")
    print(f"verdict: success ({fit.message}){si_note}; RMS residual {fit.residual / s:.4g} {sn}, "
          f"{fit.degrees_of_freedom} degrees of freedom; mass written "
          f"{units.value('mass', rigid)} = total {units.value('mass', fit.mass)} - "
          f"added_mass {units.value('mass', model.added_mass)}")
    print("wrote " + " and ".join(str(p) for p in written))
    return EXIT_OK


# -- entry point ----------------------------------------------------------------------


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser that reads ``-50e3`` as a number, not as an option.

    argparse takes an argument that starts with ``-`` for an option unless it looks
    like ``-5`` or ``-.5``; ``--thrust -50e3`` and ``--u0 -1.5e-1`` would be usage
    errors. No option of fuzzyship looks like a number, so every float is a value.
    """

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        self.option_names = []  # every --option, for the closest one to a typo
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(
            r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|nan)$")

    def add_argument(self, *args, **kwargs):
        action = super().add_argument(*args, **kwargs)
        self.option_names.extend(action.option_strings)
        return action

    def error(self, message):
        # argparse's "invalid choice" for a command names neither the command meant
        # nor, for an option put before it (fuzzyship --rpm 120 simulate), the option
        choice = re.match(r"argument COMMAND: invalid choice: '(.*?)'", message)
        commands = getattr(self, "commands", None)
        if choice and commands:
            message += _command_hint(choice.group(1), commands,
                                     getattr(self, "given", None) or sys.argv[1:])
        super().error(message)


def _command_hint(word: str, commands: dict, given: list) -> str:
    """Why ``word`` stands where a command should: a misspelt command, or the value of
    an option given before the command (the options follow it)."""
    close = did_you_mean(word, commands, cutoff=0.6)
    if close:
        return close
    given = [str(a) for a in given]
    at = given.index(word) if word in given else -1
    option = given[at - 1] if at > 0 and given[at - 1].startswith("-") else None
    if option is None:
        return ""
    command = next((a for a in given[at:] if a in commands), None)
    if command is None:
        return f" ({option!r} comes before a command; options go after the command)"
    typed = option.split("=")[0]
    names = commands[command].option_names
    meant = typed if typed in names else did_you_mean(typed, names, cutoff=0.7,
                                                      style="{}")
    if not meant:
        return (f" ({option!r} comes before the command {command!r}, and {command} has no "
                f"such option: 'fuzzyship {command} --help' lists its options)")
    return (f" ({option!r} comes before the command {command!r}; options go after it: "
            f"fuzzyship {command} ... {meant} {word})")


def build_parser() -> argparse.ArgumentParser:
    """The ``fuzzyship`` argument parser with every sub-command."""
    from .montecarlo import CHUNK_SIZE
    parser = _Parser(
        prog="fuzzyship",
        description="Takagi-Sugeno ship surge model with guaranteed secant/tangent speed bounds.",
        epilog="Exit codes: 0 ok, 1 a bound left the speed range, 2 bad input, 3 internal error.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    progress_help = "show a progress bar on stderr (default: when stderr is a terminal)"

    p = sub.add_parser("simulate", help="run a manoeuvre set; print a summary, write CSV and PNG",
                       description="Simulate the config's manoeuvres (or the standard set: "
                                   "acceleration from rest, regime steps, zero-thrust stop) "
                                   "with guaranteed bounds and the exact non-linear reference. "
                                   "Speeds and thrust are shown in the file's units.")
    p.add_argument("config", help="YAML model config")
    p.add_argument("-o", "--output",
                   help="output folder, refused if it exists unless --force (default: "
                        "<config>_simulation)")
    p.add_argument("--force", action="store_true",
                   help="overwrite simulation.csv and simulation.png in an existing output "
                        "folder (default: refuse)")
    p.add_argument("-m", "--manoeuvre", action="append",
                   help="run only this manoeuvre, repeatable (default: all)")
    p.add_argument("--thrust", type=float, nargs="+", metavar="T",
                   help="simulate this net-thrust programme instead [config force unit, N "
                        "by default], negative values allowed: values at --times, joined "
                        "linearly; a time given twice is a step (default: none)")
    p.add_argument("--rpm", type=float, nargs="+", metavar="N",
                   help="simulate this shaft-speed programme instead [rev/min]; needs a "
                        "propeller (default: none)")
    p.add_argument("--times", type=float, nargs="+", metavar="S",
                   help="corner times [s] of --thrust/--rpm, non-decreasing; a repeated time "
                        "is a jump, e.g. --times 0 10 10 --thrust 1e5 1e5 3e5 (default: 0)")
    p.add_argument("--u0", type=float, default=None,
                   help="start speed for --thrust/--rpm [config speed unit, m/s by default] "
                        "(default: 0.0)")
    p.add_argument("--duration", type=float,
                   help="simulated time for --thrust/--rpm [s] (default: the longest of "
                        "the file's manoeuvres, or of the standard set)")
    p.add_argument("--steps", type=int, default=801,
                   help="output samples per manoeuvre (default: %(default)s)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help=progress_help)
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("tune", help="tune membership parameters; write a tuned YAML",
                       description="Tune the parameters marked with 'tune:' (if none is "
                                   "marked: only the membership corners where neighbouring "
                                   "regimes overlap, within that overlap) and write the "
                                   "config with only those numbers changed, rounded to the "
                                   "digits that matter; comments, key order and units are "
                                   "kept. When tuning cannot help, nothing is written unless "
                                   "--force.")
    p.add_argument("config", help="YAML model config")
    p.add_argument("-o", "--output", required=True,
                   help="where to write the tuned YAML, refused if it exists unless --force "
                        "(required)")
    p.add_argument("--force", action="store_true",
                   help="write even when tuning cannot help, and overwrite an existing -o "
                        "file (default: refuse both)")
    p.add_argument("--objective", choices=["resistance", "speed"], default="resistance",
                   help="(default: %(default)s) worst-case nominal resistance error, or "
                        "worst speed error against the exact model on the manoeuvres, shown "
                        "in the file's force and speed units")
    p.add_argument("--nodes", action="store_true",
                   help="also move the rule nodes (default: keep them)")
    p.add_argument("--maxiter", type=int, default=20,
                   help="most optimizer iterations; it may stop earlier (default: "
                        "%(default)s)")
    p.add_argument("--max-evaluations", type=int, default=None,
                   help="cap on objective evaluations (default: 100 per variable + 200)")
    p.add_argument("--min-gain", type=float, default=0.01,
                   help="smallest relative gain of the objective worth writing (default: "
                        "%(default)s, i.e. 1 %%)")
    p.add_argument("--round-rtol", type=float, default=0.001,
                   help="round the tuned numbers to the fewest significant digits that keep "
                        "the objective within this relative tolerance of the optimum "
                        "(default: %(default)s)")
    p.add_argument("--no-round", action="store_true",
                   help="write every digit of the tuned numbers (default: round)")
    p.add_argument("--steps", type=int, default=201,
                   help="samples per manoeuvre for --objective speed (default: %(default)s)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help=progress_help)
    p.set_defaults(func=cmd_tune)

    p = sub.add_parser("check", help="validate a config; list its rules and bands",
                       description="Validate a config and list its resistance law, regimes, "
                                   "rules and bands, in the file's units with SI beside them.")
    p.add_argument("config", help="YAML model config")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("paper", help="reproduce the paper's tables and figures",
                       description="Reproduce the tables and figures of Mielewczyk (2013).")
    p.add_argument("-o", "--output", default="figures",
                   help="folder for fig_1_1.png and fig_2_1.png, refused if it exists unless "
                        "--force (default: %(default)s)")
    p.add_argument("--force", action="store_true",
                   help="overwrite the figures in an existing folder (default: refuse)")
    p.add_argument("--variant", choices=["paper", "exact"], default="paper",
                   help="evaluate the formulas with the paper's rounded constants or exactly "
                        "(default: %(default)s)")
    p.set_defaults(func=cmd_paper)
    p = sub.add_parser(
        "montecarlo", help="many random scenarios with their bounds: CSV and histograms",
        description="Draw N scenarios and simulate each with its guaranteed bounds: start "
                    "speed uniform on the lower half of the speed range (or --u0), a "
                    "constant thrust uniform on [0, R(0.9 x top speed)] (or a shaft speed "
                    "with --rpm), and every interval of the model's uncertainty uniformly. "
                    "Writes OUT/montecarlo.csv "
                    "(one row per scenario: inputs, mass being the total mass with the "
                    "added mass, final/minimum/maximum of each line, ok; "
                    "in the file's units, each named in its column) "
                    "and OUT/montecarlo.png (histograms of the final speeds). With "
                    "--scheduler the chunks run on a dask.distributed cluster "
                    '(pip install "fuzzyship[scale]").')
    p.add_argument("config", help="YAML model config")
    p.add_argument("--scenarios", "-n", type=int, required=True, metavar="N",
                   help="number of scenarios (required)")
    p.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="output folder for montecarlo.csv and montecarlo.png (required)")
    p.add_argument("--force", action="store_true",
                   help="write into an existing OUT (default: refuse)")
    p.add_argument("--seed", type=int, default=0,
                   help="seed of the random scenarios (default: %(default)s)")
    p.add_argument("--u0", type=float, default=None,
                   help="start every scenario at this speed [config speed unit] (default: "
                        "uniform on the lower half of the speed range)")
    p.add_argument("--rpm", type=float, nargs="+", metavar="RPM",
                   help="LOW [HIGH]: a constant shaft speed per scenario instead of a "
                        "thrust, uniform on [LOW, HIGH] [rev/min] (one value: the same for "
                        "all), through the "
                        "config's propeller; its wake and thrust-deduction intervals are "
                        "then drawn too (default: a net thrust)")
    p.add_argument("--duration", type=float, default=1000.0,
                   help="simulated time [s] (default: %(default)s)")
    p.add_argument("--chunk-size", type=int, default=CHUNK_SIZE,
                   help="scenarios per simulate call and per task on a cluster (default: "
                        "%(default)s)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="address of a dask.distributed scheduler, e.g. tcp://host:8786 "
                        "(default: run in this process)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="show a tqdm progress bar on stderr (default: when stderr is a "
                        "terminal)")
    p.set_defaults(func=cmd_montecarlo)

    p = sub.add_parser(
        "fit", help="fit resistance and mass to speed-trial CSVs; write the fitted YAML",
        description="Fit the hull resistance R(u) and, unless --mass is given, the total "
                    "mass of m du/dt = T - R(u) to recorded speed trials by output-error "
                    "least squares (docs/fit.md). Each RUN.csv has columns t, u and thrust "
                    "or rpm, units in the column names (u_kn, thrust_kN, ...); rpm runs use "
                    "the config's propeller. Prints each parameter with its standard error "
                    "and confidence interval and each run's RMS residual, then writes the "
                    "config with the fitted resistance and mass (in the file's units, "
                    "comments kept) and, with --plot, a figure of measured against fitted "
                    "speed.")
    p.add_argument("runs", nargs="+", metavar="RUN.csv",
                   help="speed-trial records, one run per file; beside a config in other "
                        "units than m/s and N, the u and thrust columns must name theirs "
                        "(u_knots, thrust_kN)")
    p.add_argument("--config", required=True, metavar="SHIP.yaml",
                   help="the ship's YAML config: its propeller drives rpm runs, and it is "
                        "the file rewritten with the fit (required)")
    p.add_argument("-o", "--output", required=True, metavar="FITTED.yaml",
                   help="where to write the fitted config, refused if it exists unless "
                        "--force (required)")
    p.add_argument("--law", default="power", metavar="{power,quadratic,polynomial}",
                   help="R = c u|u|^(l-1) with c and l fitted, c u|u|, or sum_k c_k u|u|^(k-1) "
                        "(default: %(default)s)")
    p.add_argument("--degree", type=int, default=None, metavar="K",
                   help="polynomial degree, required with --law polynomial (default: none)")
    p.add_argument("--mass", type=float, default=None, metavar="MASS",
                   help="total mass, added mass included, held fixed, in the file's mass "
                        "unit (kg unless its units: say otherwise); within a factor of 10 "
                        "of the file's (default: fitted)")
    p.add_argument("--noise", type=float, default=None, metavar="SIGMA",
                   help="the speed log's noise, its standard deviation, in the config's "
                        "speed unit (its units: section, not the runs' column names): a fit "
                        "whose RMS residual is more than 5 times it fails, and a success says "
                        "how it compares with the samples' own; give it for correlated noise "
                        "(waves, a filtered log) (default: estimated from the samples' second "
                        "differences)")
    p.add_argument("--plot", default=None, metavar="FIG.png",
                   help="also write measured against fitted speed per run, with residuals "
                        "(default: no figure)")
    p.add_argument("--force", action="store_true",
                   help="overwrite an existing -o or --plot file (default: refuse)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help=progress_help)
    p.set_defaults(func=cmd_fit)
    parser.commands = sub.choices  # name -> its parser, for errors in its own usage
    return parser


def _one_line(text) -> str:
    return " ".join(str(text).split())


@contextlib.contextmanager
def _one_line_warnings(command: str):
    """Show each distinct warning once, as one line naming the command, not Python's
    two lines with a source path inside the library (a hull-particular warning is
    raised at every evaluation of the curve)."""
    seen = set()

    def show(message, category, filename, lineno, file=None, line=None):
        text = f"fuzzyship {command}: warning: {_one_line(message)}"
        if text not in seen:
            seen.add(text)
            print(text, file=sys.stderr)

    with warnings.catch_warnings():  # the filters stay the user's (-W, PYTHONWARNINGS)
        warnings.showwarning = show
        yield


#: The commands that run the engine, and so compile it on a first run.
_COMPILING = ("simulate", "tune", "montecarlo")


def _engine_is_cold(enabled: bool | None = None, *, parallel: bool = False) -> bool:
    """Whether numba's cache holds no compiled engine (its index is missing or older
    than ``engine.py``), shown only when stderr is a terminal unless ``enabled``: the
    serial batch kernel a small run compiles, and with ``parallel`` the parallel one of
    a run of many scenarios too."""
    if enabled is None:
        isatty = getattr(sys.stderr, "isatty", None)
        enabled = bool(isatty and isatty())
    if not enabled:
        return False
    from . import engine

    try:  # numba's cache layout: a missing piece means no verdict, not an error
        kernels = (engine.integrate_serial, engine.integrate_batch)[:2 if parallel else 1]
        built = Path(engine.__file__).stat().st_mtime
        for kernel in kernels:
            index = Path(kernel._cache._cache_file._index_path)
            if not index.exists() or index.stat().st_mtime < built:
                return True
        return False
    except (AttributeError, OSError):
        return False


def _runs_parallel(args) -> bool:
    """Whether the command's runs take the engine's parallel kernel: a Monte Carlo with
    a chunk of at least :data:`~fuzzyship.engine.PARALLEL_BATCH_MIN` scenarios (the
    warm-up's sizes, :func:`_warm_up_sizes`); an invalid count is reported later."""
    if args.command != "montecarlo":
        return False
    from .engine import PARALLEL_BATCH_MIN

    scenarios, chunk = getattr(args, "scenarios", 0), getattr(args, "chunk_size", 0)
    return (isinstance(scenarios, int) and isinstance(chunk, int) and scenarios > 0
            and chunk > 0 and PARALLEL_BATCH_MIN in _warm_up_sizes(scenarios, chunk))


def main(argv=None) -> int:
    """Run the console script with ``argv`` (default ``sys.argv[1:]``); return the exit
    code instead of exiting, so that it can be called from Python and tests."""
    parser = build_parser()
    try:
        parser.given = list(sys.argv[1:] if argv is None else argv)
        args, unknown = parser.parse_known_args(argv)
        if unknown:  # in the usage of the parser it was given to, with the closest option
            given = [str(a) for a in (sys.argv[1:] if argv is None else argv)]
            head = given[:given.index(args.command)] if args.command in given else []
            where = parser if unknown[0] in head else parser.commands[args.command]
            first = next((u for u in unknown if u.startswith("--")), None)
            hint = ""
            if first is not None:
                typed = first.split("=")[0]
                # an abbreviation (--dur) is not taken, but points to its option
                longer = [o for o in where.option_names if o.startswith(typed)]
                hint = (f" (did you mean {longer[0]!r}? options are not abbreviated)"
                        if len(longer) == 1 else did_you_mean(typed, where.option_names,
                                                              cutoff=0.7))
                if not hint and where is parser:  # the command's option, put before it
                    close = did_you_mean(typed, parser.commands[args.command].option_names,
                                         cutoff=0.7, style="{!r}")
                    if close:
                        hint = (f" (did you mean {close}, an option of {args.command}? it "
                                "goes after the command)")
            where.error(f"unrecognized arguments: {' '.join(unknown)}{hint}")
        if args.command in _COMPILING and _engine_is_cold(parallel=_runs_parallel(args)):
            print("fuzzyship: compiling the simulation engine, once per installation "
                  "(15-30 s; later runs load it from numba's cache)", file=sys.stderr)
    except SystemExit as exc:  # --help, --version and usage errors (exit 2)
        return exc.code if isinstance(exc.code, int) else EXIT_INPUT
    try:
        with _one_line_warnings(args.command):
            return args.func(args)
    except FuzzyshipError as exc:
        if len(getattr(exc, "problems", ())) > 1:
            # every problem of a file at once, one per line as ConfigError.several
            # lists them, each naming its key
            head, *items = str(exc).splitlines()
            print(f"fuzzyship {args.command}: error: {head}", file=sys.stderr)
            for item in items:
                print(item.rstrip(), file=sys.stderr)
        else:
            print(f"fuzzyship {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_INPUT
    except Warning as exc:  # -W error turned one into an exception: the user's choice
        print(f"fuzzyship {args.command}: error: {type(exc).__name__} (a warning, raised "
              f"as an error by -W or PYTHONWARNINGS): {_one_line(exc)}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print(f"fuzzyship {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `fuzzyship check x.yaml | head`: the reader left
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # no second error when Python flushes
        return 141
    except Exception as exc:  # noqa: BLE001 - the last line of defence for a CLI
        print(f"fuzzyship {args.command}: internal error: {type(exc).__name__}: "
              f"{_one_line(exc)}. Please report this with the config that caused it.",
              file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
