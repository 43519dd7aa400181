"""The ``fuzzyship`` console script.

Commands
--------
``fuzzyship simulate CONFIG``  run a manoeuvre set; print a summary, write CSV and PNG
``fuzzyship tune CONFIG -o OUT``  tune the memberships; write a tuned YAML
``fuzzyship check CONFIG``     validate a config; list its rules and bands
``fuzzyship paper``            reproduce the paper's tables and figures

Exit codes: 0 success, 1 a guarantee did not hold (a bound left the speed range),
2 bad input (config, arguments), 3 an unexpected internal error.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np

from .errors import DomainWarning, FuzzyshipError

EXIT_OK, EXIT_GUARANTEE, EXIT_INPUT, EXIT_INTERNAL = 0, 1, 2, 3


class Progress:
    """A minimal text progress bar on stderr (silent when stderr is not a terminal
    unless forced), so long work shows it is alive without another dependency."""

    def __init__(self, total: int, label: str, enabled: bool | None = None):
        self.total, self.label, self.count = max(total, 1), label, 0
        self.enabled = sys.stderr.isatty() if enabled is None else enabled

    def update(self, n: int = 1):
        self.count += n
        if self.enabled:
            done = int(30 * self.count / self.total)
            sys.stderr.write(f"\r{self.label} [{'#' * done}{'.' * (30 - done)}] "
                             f"{self.count}/{self.total}")
            sys.stderr.flush()

    def close(self):
        if self.enabled:
            sys.stderr.write("\n")


def _table(rows, headers) -> str:
    cells = [[str(h) for h in headers]] + [[str(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    lines = [fmt.format(*cells[0]), "  ".join("-" * w for w in widths)]
    lines += [fmt.format(*r) for r in cells[1:]]
    return "\n".join(lines)


# -- commands -------------------------------------------------------------------------


def cmd_check(args) -> int:
    from .config import load_config, model_from_dict

    loaded = model_from_dict(load_config(args.config), file=args.config)
    model = loaded.model
    print(f"{args.config}: OK - {model!r}")
    print(f"total mass {model.total_mass:.6g} kg, speed range {list(model.speed_range)} m/s, "
          f"tolerance {model.tolerance:g} m/s")
    rows = [
        (i, r.regime, f"[{r.interval[0]:.4g}, {r.interval[1]:.4g}]", f"{r.slope:.6g}",
         f"{r.lower_intercept:.6g}", f"{r.nominal_intercept:.6g}", f"{r.upper_intercept:.6g}",
         f"{r.speed_band:.4g}")
        for i, r in enumerate(model.rules)
    ]
    print(_table(rows, ["rule", "regime", "interval [m/s]", "slope [N s/m]", "lower [N]",
                        "nominal [N]", "upper [N]", "band [m/s]"]))
    band = model.a_priori_band
    print(f"worst rule band {model.worst_band:.4g} m/s; a-priori blended band "
          f"{band:.4g} m/s (g = {model.force_gap:.4g} N, s = {model.contraction_rate:.4g} N s/m)")
    return EXIT_OK


def _manoeuvre_inputs(model, manoeuvre, steps):
    t = np.linspace(0.0, manoeuvre.duration, steps)
    values = np.interp(t, manoeuvre.times, manoeuvre.values)
    if manoeuvre.kind == "thrust":
        return {"thrust": values}, t
    return {"rpm": values}, t


def cmd_simulate(args) -> int:
    from .config import load_config, model_from_dict
    from .manoeuvres import standard_manoeuvres

    loaded = model_from_dict(load_config(args.config), file=args.config)
    model = loaded.model
    manoeuvres = loaded.manoeuvres or standard_manoeuvres(model)
    if args.manoeuvre:
        wanted = set(args.manoeuvre)
        unknown = wanted - {m.name for m in manoeuvres}
        if unknown:
            names = [m.name for m in manoeuvres]
            raise FuzzyshipError(f"unknown manoeuvre(s) {sorted(unknown)}; available: {names}")
        manoeuvres = tuple(m for m in manoeuvres if m.name in wanted)
    out = Path(args.output or Path(args.config).stem + "_simulation")
    out.mkdir(parents=True, exist_ok=True)
    results = []
    progress = Progress(len(manoeuvres), "simulating", enabled=args.progress)
    broken = False
    for m in manoeuvres:
        inputs, t = _manoeuvre_inputs(model, m, args.steps)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", DomainWarning)
            res = model.simulate(t=t, u0=m.u0, reference=True, **inputs)
        for w in caught:
            print(f"warning: {m.name}: {w.message}", file=sys.stderr)
        broken |= not res.ok
        enclosed = bool(np.all((res.lower <= res.reference) & (res.reference <= res.upper)))
        results.append((m, res, enclosed))
        progress.update()
    progress.close()

    rows = []
    for m, res, enclosed in results:
        times = res.regime_time()
        rows.append((
            m.name,
            f"{np.max(res.width):.4g}",
            f"{np.max(np.abs(res.nominal_error)):.4g}",
            "yes" if enclosed and res.ok else "NO",
            ", ".join(f"{k} {v:.4g}" for k, v in times.items()),
        ))
    print(f"{model.name}: {len(model.rules)} rules, worst rule band {model.worst_band:.4g} m/s, "
          f"a-priori band {model.a_priori_band:.4g} m/s")
    print(_table(rows, ["manoeuvre", "max band [m/s]", "max |nominal - exact| [m/s]",
                        "enclosed", "time in regime [s]"]))

    csv = out / "simulation.csv"
    with csv.open("w", encoding="utf-8") as fh:
        fh.write("manoeuvre,t_s,nominal_m_s,lower_m_s,upper_m_s,exact_m_s,a_priori_band_m_s\n")
        for m, res, _ in results:
            for row in zip(res.t, res.nominal, res.lower, res.upper, res.reference, res.band):
                fh.write(m.name + "," + ",".join(f"{x:.10g}" for x in row) + "\n")
    png = out / "simulation.png"
    from .plot import save_simulation_figure

    save_simulation_figure([(m.name, res) for m, res, _ in results], png)
    print(f"wrote {csv} and {png}")
    return EXIT_GUARANTEE if broken else EXIT_OK


def cmd_tune(args) -> int:
    from .tune import tune_file

    progress = Progress(args.maxiter, "tuning", enabled=args.progress)
    report = tune_file(args.config, args.output, objective=args.objective,
                       tune_nodes=args.nodes, maxiter=args.maxiter,
                       callback=lambda *_: progress.update())
    progress.close()
    print(report.summary())
    print(f"wrote {args.output}")
    return EXIT_OK


def cmd_paper(args) -> int:
    from .paper import main as paper_main

    paths = paper_main(args.output)
    for p in paths:
        print(f"wrote {p}")
    return EXIT_OK


# -- entry point ----------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="fuzzyship",
        description="Takagi-Sugeno ship surge model with guaranteed secant/tangent speed bounds.",
        epilog="Exit codes: 0 ok, 1 a bound left the speed range, 2 bad input, 3 internal error.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("simulate", help="run a manoeuvre set; print a summary, write CSV and PNG")
    p.add_argument("config", help="YAML model config")
    p.add_argument("-o", "--output", help="output folder (default: <config>_simulation)")
    p.add_argument("-m", "--manoeuvre", action="append",
                   help="run only this manoeuvre (repeatable)")
    p.add_argument("--steps", type=int, default=801, help="output samples per manoeuvre")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="show a progress bar (default: when stderr is a terminal)")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("tune", help="tune membership parameters; write a tuned YAML")
    p.add_argument("config", help="YAML model config")
    p.add_argument("-o", "--output", required=True, help="where to write the tuned YAML")
    p.add_argument("--objective", choices=["resistance", "speed"], default="resistance",
                   help="worst-case nominal resistance error, or speed error on manoeuvres")
    p.add_argument("--nodes", action="store_true", help="also move the rule nodes")
    p.add_argument("--maxiter", type=int, default=60, help="optimizer iterations")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="show a progress bar (default: when stderr is a terminal)")
    p.set_defaults(func=cmd_tune)

    p = sub.add_parser("check", help="validate a config; list its rules and bands")
    p.add_argument("config", help="YAML model config")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("paper", help="reproduce the paper's tables and figures")
    p.add_argument("-o", "--output", default="figures", help="folder for the figures")
    p.set_defaults(func=cmd_paper)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except FuzzyshipError as exc:
        print(f"fuzzyship {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        return 130
    except Exception as exc:  # noqa: BLE001 - the last line of defence for a CLI
        print(f"fuzzyship {args.command}: internal error: {type(exc).__name__}: {exc}\n"
              "Please report this with the config that caused it.", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
