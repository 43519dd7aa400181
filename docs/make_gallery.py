"""Regenerate the figures in ``docs/gallery`` from the package itself.

Run from anywhere: ``python docs/make_gallery.py`` (add ``-o DIR`` for another
folder). It writes

* ``fig_1_1.png``, ``fig_2_1.png``: the paper's figures (Mielewczyk 2013);
* ``memberships.png``, ``resistance.png``, ``simulation.png``, ``tuning.png``: the
  container ship of ``configs/container_ship.yaml``;
* ``band_vs_rules.png``: minimal against uniform partitions of the paper's curve.

Figures are built on :class:`matplotlib.figure.Figure` (no pyplot, no display).
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import numpy as np

from fuzzyship import config, paper, plot
from fuzzyship.errors import DomainWarning
from fuzzyship.linearize import linearize
from fuzzyship.tune import tune

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "container_ship.yaml"
NAMES = ("fig_1_1", "fig_2_1", "memberships", "resistance", "simulation", "band_vs_rules",
         "tuning")


def paper_figures(out: Path) -> list[Path]:
    """Fig. 1.1 (secant and tangent on [1, 4]) and Fig. 2.1 (bounds over time)."""
    fig, ax = plot.new_figure()
    plot.plot_linearization(paper.CURVE, linearize(paper.CURVE, *paper.SPEED_RANGE), ax=ax)
    ax.set_title("Fig. 1.1: secant Sc and tangent St of R = y² on [1, 4]")
    p1 = plot.save_figure(fig, out / "fig_1_1.png")

    grid = np.linspace(0.0, 4.0, 801)
    fig, ax = plot.new_figure(7.0, 4.6)
    plot.plot_bounds(paper.single_range_bounds(grid), exact=paper.exact_solution, ax=ax,
                     label="[1, 4]", show_breakpoints=False, linestyle="--")
    plot.plot_bounds(paper.subinterval_result(grid), ax=ax, label="[2, 4], [1.2, 2], [2, 4]")
    ax.set_title("Fig. 2.1: exact yd and bounds on [1, 4] and on sub-intervals")
    p2 = plot.save_figure(fig, out / "fig_2_1.png")
    return [p1, p2]


def ship_figures(out: Path) -> list[Path]:
    """Memberships, resistance, a simulation and a tuning run of the container ship."""
    loaded = config.load(CONFIG)
    model = loaded.model
    paths = []

    fig, ax = plot.new_figure(8.0, 4.4)
    plot.plot_memberships(model, ax=ax, hats=True)
    fig.suptitle(f"{model.name}: regimes, rule weights and the intervals of its "
                 f"{len(model.rules)} rules")
    paths.append(plot.save_figure(fig, out / "memberships.png"))

    fig, (top, bottom) = plot.new_figure(7.0, 6.4, nrows=2, sharex=True)
    plot.plot_resistance(model, ax=top)
    plot.plot_resistance(model, ax=bottom, deviation=True)
    top.set_xlabel("")
    top.set_title(f"{model.name}: R(u) and its TS bounds")
    bottom.set_title(f"minus R(u): the band of {len(model.rules)} rules, tolerance "
                     f"{model.tolerance:g} m/s", fontsize="medium")
    paths.append(plot.save_figure(fig, out / "resistance.png"))

    # from rest to 120 rpm: manoeuvring, then sea regime
    manoeuvre = loaded.manoeuvres[0]
    t, inputs = manoeuvre.inputs(801)
    with warnings.catch_warnings():
        warnings.simplefilter("error", DomainWarning)  # the gallery shows a valid enclosure
        result = model.simulate(t=t, u0=manoeuvre.u0, reference=True, **inputs)
    fig, (top, bottom) = plot.new_figure(7.0, 6.4, nrows=2, sharex=True)
    plot.plot_simulation(result, ax=top)
    plot.plot_simulation(result, ax=bottom, deviation=True)
    top.set_xlabel("")
    top.set_title(f"{model.name}: {manoeuvre.name} from rest")
    bottom.set_title("minus the exact speed: the guaranteed band", fontsize="medium")
    bottom.get_legend().remove()  # the same entries as above
    paths.append(plot.save_figure(fig, out / "simulation.png"))

    # the speed objective: the resistance one cannot move this ship's worst error,
    # which lies where only the sea regime fires (see notebook 02)
    _, report = tune(model, "speed", free=loaded.tune or None, maxiter=1)
    fig, axes = plot.new_figure(7.0, 6.0, nrows=2, sharex=True)
    plot.plot_tuning(report, ax=axes)
    paths.append(plot.save_figure(fig, out / "tuning.png"))
    return paths


def partition_figure(out: Path) -> Path:
    fig, ax = plot.new_figure()
    plot.plot_band_vs_rules(paper.CURVE, *paper.SPEED_RANGE, np.geomspace(1e-3, 0.45, 12),
                            ax=ax)
    ax.set_title("R = y² on [1, 4]: fewest sub-intervals for a given band")
    return plot.save_figure(fig, out / "band_vs_rules.png")


def main(out_dir=None) -> list[Path]:
    out = Path(out_dir) if out_dir is not None else Path(__file__).resolve().parent / "gallery"
    out.mkdir(parents=True, exist_ok=True)
    return paper_figures(out) + ship_figures(out) + [partition_figure(out)]


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", help="folder for the PNG files (default docs/gallery)")
    for path in main(parser.parse_args().output):
        print(f"wrote {path}")
