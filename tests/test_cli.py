"""Tests of the ``fuzzyship`` console script (fuzzyship.cli)."""

from __future__ import annotations

import csv
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from fuzzyship import cli, engine
from fuzzyship.cli import EXIT_GUARANTEE, EXIT_INPUT, EXIT_INTERNAL, EXIT_OK
from fuzzyship.config import load_model
from helpers import assert_one_line_error, run

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
PAPER = CONFIGS / "paper_example.yaml"

SMALL = {
    "name": "small ship",
    "mass": 1000.0,
    "resistance": {"law": "power", "coefficient": 50.0, "exponent": 2.0},
    "speed_range": [0.0, 10.0],
    "tolerance": 0.2,
    "regimes": [
        {"name": "slow", "membership": {"shape": "trapmf", "params": [0.0, 0.0, 4.0, 6.0]},
         "tune": {"free": [2, 3], "bounds": [[3.0, 5.5], [5.5, 8.0]]}},
        {"name": "fast", "membership": {"shape": "trapmf", "params": [4.0, 6.0, 10.0, 10.0]}},
    ],
    "manoeuvres": [{"name": "push", "thrust": [1500.0], "times": [0.0], "u0": 1.0,
                    "duration": 30.0}],
}


def write(tmp_path, data, name="small.yaml") -> Path:
    path = tmp_path / name
    path.write_text("# a small test ship\n" + yaml.safe_dump(data, sort_keys=False))
    return path






# --- help and usage -------------------------------------------------------------------------


@pytest.mark.parametrize("argv", [["--help"], ["simulate", "--help"], ["tune", "--help"],
                                  ["check", "--help"], ["paper", "--help"],
                                  ["fit", "--help"]])
def test_every_command_has_help(capsys, argv):
    code, out, err = run(capsys, *argv)
    assert code == EXIT_OK
    assert out.startswith("usage: fuzzyship")
    assert err == ""


def test_top_level_help_lists_commands_and_exit_codes(capsys):
    _, out, _ = run(capsys, "--help")
    for word in ("simulate", "tune", "check", "paper", "fit", "Exit codes"):
        assert word in out


def test_version(capsys):
    code, out, _ = run(capsys, "--version")
    assert code == EXIT_OK and out.startswith("fuzzyship 0.")


@pytest.mark.parametrize("argv", [[], ["fly"], ["check"], ["tune", str(PAPER)],
                                  ["simulate", str(PAPER), "--steps", "many"]])
def test_usage_errors_exit_2(capsys, argv):
    code, out, err = run(capsys, *argv)
    assert code == EXIT_INPUT
    assert "usage: fuzzyship" in err and "Traceback" not in err


def test_a_misspelt_option_gets_its_commands_usage_and_the_closest_option(capsys):
    # a new user's review: `simulate ... --rmp 120` printed the top-level usage
    code, _, err = run(capsys, "simulate", str(PAPER), "--rmp", "120")
    assert code == EXIT_INPUT
    assert err.startswith("usage: fuzzyship simulate ")
    assert err.rstrip().endswith("fuzzyship simulate: error: unrecognized arguments: --rmp "
                                 "120 (did you mean '--rpm'?)")
    _, _, err = run(capsys, "simulate", str(PAPER), "--bogus")
    assert err.rstrip().endswith("unrecognized arguments: --bogus")  # nothing close
    _, _, err = run(capsys, "simulate", str(PAPER), "--thrust", "1", "--dur", "5")
    assert err.rstrip().endswith("--dur 5 (did you mean '--duration'? options are not "
                                 "abbreviated)")
    # one given before the command is the top level's (a maintainer's review)
    _, _, err = run(capsys, "--rmp", "simulate", str(PAPER))
    assert err.rstrip().endswith("--rmp (did you mean '--rpm', an option of simulate? it "
                                 "goes after the command)")
    # and with its value, argparse takes the value for the command
    _, _, err = run(capsys, "--rmp", "120", "simulate", str(PAPER))
    assert err.rstrip().endswith("invalid choice: '120' (choose from 'simulate', 'tune', "
                                 "'check', 'paper', 'montecarlo', 'fit') ('--rmp' comes "
                                 "before the command 'simulate'; options go after it: "
                                 "fuzzyship simulate ... --rpm 120)")
    _, _, err = run(capsys, "--steps", "9", "check", str(PAPER))
    assert err.rstrip().endswith("('--steps' comes before the command 'check', and check "
                                 "has no such option: 'fuzzyship check --help' lists its "
                                 "options)")
    _, _, err = run(capsys, "simulat", str(PAPER))
    assert err.rstrip().endswith("(did you mean 'simulate'?)")
    _, _, err = run(capsys, "--vresion", "simulate", str(PAPER))
    assert err.startswith("usage: fuzzyship [-h]")
    assert err.rstrip().endswith("fuzzyship: error: unrecognized arguments: --vresion (did "
                                 "you mean '--version'?)")


def test_a_first_run_says_that_it_compiles_the_engine(capsys, monkeypatch, tmp_path):
    # a new user's review: a fresh install's first simulate was silent for 24 s
    monkeypatch.setattr(cli, "_engine_is_cold", lambda **_: True)
    _, _, err = run(capsys, "simulate", str(PAPER), "-o", str(tmp_path / "out"), "-m", "x")
    assert err.startswith("fuzzyship: compiling the simulation engine, once per "
                          "installation (15-30 s; later runs load it from numba's cache)\n")
    _, _, err = run(capsys, "check", str(PAPER))
    assert "compiling" not in err  # check does not run the engine
    monkeypatch.undo()
    assert cli._engine_is_cold(enabled=False) is False  # not a terminal: nothing shown
    assert isinstance(cli._engine_is_cold(enabled=True), bool)
    # a warm cache: both kernels are in it once each has run (16 scenarios: the parallel)
    import numpy as np

    small = load_model(PAPER)
    small.simulate(1.0, [0.0, 1.0], 2.0)
    small.simulate(1.0, [0.0, 1.0], np.full(engine.PARALLEL_BATCH_MIN, 2.0))
    assert cli._engine_is_cold(enabled=True, parallel=True) is False
    # the note asks about the parallel kernel only for a Monte Carlo whose chunks take it
    parser = cli.build_parser()
    big = engine.PARALLEL_BATCH_MIN
    out = ["-o", str(tmp_path / "mc.csv")]
    for argv, parallel in ((["montecarlo", str(PAPER), "-n", str(big)], True),
                           (["montecarlo", str(PAPER), "-n", str(big - 1)], False),
                           (["montecarlo", str(PAPER), "-n", "1000", "--chunk-size", "8"],
                            False),
                           (["montecarlo", str(PAPER), "-n", "-5"], False)):
        assert cli._runs_parallel(parser.parse_args(argv + out)) is parallel, argv
    assert cli._runs_parallel(parser.parse_args(["simulate", str(PAPER)])) is False


# --- check ------------------------------------------------------------------------------------


@pytest.mark.parametrize("path", sorted(CONFIGS.glob("*.yaml")), ids=lambda p: p.stem)
def test_check_lists_rules_and_bands(capsys, path):
    code, out, err = run(capsys, "check", path)
    assert code == EXIT_OK, err
    model = load_model(path)
    assert f"{path}: OK - {model.name}" in out
    assert "band [m/s]" in out and "worst rule band" in out
    for r in model.regimes:
        assert r.name in out
    rule_lines = [line for line in out.splitlines() if line.split()[:1] and
                  line.split()[0].isdigit()]
    assert len(rule_lines) == len(model.rules)
    # the headline: the steady band above 25, 50 and 75 % of the top speed (docs/band.md)
    lo, hi = model.speed_range
    rows = [line.split() for line in out.splitlines() if line.startswith("u >= ")]
    assert len(rows) == 3
    for row, frac in zip(rows, (0.25, 0.5, 0.75), strict=True):
        u = frac * hi if lo <= frac * hi else lo + frac * (hi - lo)
        # u >= 4.25 m/s  25% of top speed  0.05564 [with the file's uncertainty]
        assert row[2] == f"{u:.4g}" and row[4] == f"{frac:.0%}"
        assert row[8] == f"{model.band_above(u, {}):.4g}"
    # the global g/s is kept, second, and explained
    band_line = out.index("steady a-priori band")
    global_line = out.index(f"global a-priori band g/s = {model.a_priori_band:.4g} m/s")
    assert band_line < global_line
    assert "smallest slope" in out and "where R is flattest" in out
    assert err == ""


def test_check_shows_the_band_with_the_files_uncertainty(capsys):
    path = CONFIGS / "container_ship_uncertain.yaml"
    code, out, _ = run(capsys, "check", path)
    assert code == EXIT_OK
    model = load_model(path)
    assert ("uncertainty: resistance_factor [0.85, 1.15], mass [2.1287e+07, 2.35278e+07] kg, "
            "current [-0.5, 0] m/s, wake_fraction [0.15, 0.22], thrust_deduction [0.15, 0.2]"
            in out)
    assert "band, model [m/s]  band, with the file's uncertainty [m/s]" in out
    rows = [line.split() for line in out.splitlines() if line.startswith("u >= ")]
    assert [row[2] for row in rows] == ["4.25", "8.5", "12.75"]
    for row in rows:
        u = float(row[2])
        assert row[-2:] == [f"{model.band_above(u, {}):.4g}", f"{model.band_above(u):.4g}"]
        assert float(row[-2]) < 0.06 < 3.0 < float(row[-1]) < 3.5
    assert "the mass interval does not change a steady band" in out
    # the plain container ship has no uncertainty column
    _, plain, _ = run(capsys, "check", CONFIGS / "container_ship.yaml")
    assert "with the file's uncertainty" not in plain and "uncertainty:" not in plain


def test_check_shows_tune_specs_and_manoeuvres(capsys):
    _, out, _ = run(capsys, "check", CONFIGS / "container_ship.yaml")
    assert "tunable: manoeuvring params [2, 3]; sea params [0, 1]" in out
    assert "manoeuvres: accelerate to 120 rpm, 70 to 160 rpm, stop engine" in out


@pytest.mark.parametrize("command", ["check", "simulate", "tune"])
def test_bad_config_exits_2_with_one_clear_line(capsys, tmp_path, command):
    data = dict(SMALL, mass=-3.0)
    path = write(tmp_path, data, "broken.yaml")
    extra = ["-o", tmp_path / "out.yaml"] if command == "tune" else []
    code, out, err = run(capsys, command, path, *extra)
    assert code == EXIT_INPUT
    assert_one_line_error(err, f"fuzzyship {command}: error:", "broken.yaml", "key 'mass'",
                          "must be > 0, got -3.0")
    assert out == ""


def test_missing_and_invalid_files_exit_2(capsys, tmp_path):
    code, _, err = run(capsys, "check", tmp_path / "nope.yaml")
    assert code == EXIT_INPUT
    assert_one_line_error(err, "nope.yaml", "file not found")
    bad = tmp_path / "syntax.yaml"
    bad.write_text("mass: [1.0,\n  tolerance: :\n")
    code, _, err = run(capsys, "check", bad)
    assert code == EXIT_INPUT
    assert_one_line_error(err, "syntax.yaml", "not valid YAML at line")


def test_internal_errors_exit_3_without_traceback(capsys, monkeypatch):
    def boom(args):
        raise RuntimeError("something broke\nbadly")

    monkeypatch.setattr(cli, "cmd_check", boom)
    code, _, err = run(capsys, "check", PAPER)
    assert code == EXIT_INTERNAL
    assert_one_line_error(err, "internal error: RuntimeError: something broke badly")


def test_subprocess_python_m_and_exit_codes(tmp_path):
    """One real process: ``python -m fuzzyship`` with a bad config."""
    bad = write(tmp_path, dict(SMALL, tolerance=".inf"), "bad.yaml")
    proc = subprocess.run([sys.executable, "-m", "fuzzyship", "check", str(bad)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == EXIT_INPUT
    assert proc.stdout == ""
    assert_one_line_error(proc.stderr, "bad.yaml", "key 'tolerance'", "must be a number")


@pytest.mark.skipif(shutil.which("fuzzyship") is None, reason="console script not installed")
def test_console_script_is_installed():
    assert Path(shutil.which("fuzzyship")).name.startswith("fuzzyship")


# --- simulate ---------------------------------------------------------------------------------


def test_simulate_prints_summary_and_writes_csv_and_png(capsys, tmp_path):
    out_dir = tmp_path / "sim"
    code, out, err = run(capsys, "simulate", PAPER, "-o", out_dir, "--steps", "101")
    assert code == EXIT_OK, err
    header = next(line for line in out.splitlines() if line.startswith("manoeuvre"))
    for column in ("worst band [m/s]", "worst |nominal - exact| [m/s]", "enclosed",
                   "bounds hold", "time in regime [s]"):
        assert column in header
    for name in ("acceleration", "regime steps", "slow down"):
        assert any(line.startswith(name) for line in out.splitlines())
    assert "whole range" in out  # time spent in the single regime
    assert "\r" not in out and "\r" not in err  # no progress bar when not a terminal
    with (out_dir / "simulation.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["manoeuvre", "t_s", "nominal_m_s", "lower_m_s", "upper_m_s",
                             "exact_m_s", "a_priori_band_m_s", "net_thrust_N", "rpm",
                             "bounds_valid"]
    assert all(r["rpm"] == "" for r in rows)  # thrust programmes: no shaft speed
    assert all(r["bounds_valid"] == "1" for r in rows)
    assert {r["manoeuvre"] for r in rows} == {"acceleration", "regime steps", "slow down"}
    for r in rows:
        assert float(r["lower_m_s"]) <= float(r["exact_m_s"]) <= float(r["upper_m_s"])
    try:
        from fuzzyship.plot import save_simulation_figure  # noqa: F401
    except ImportError:
        pytest.skip("fuzzyship.plot.save_simulation_figure is not there yet")
    png = out_dir / "simulation.png"
    assert png.exists() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"wrote {out_dir / 'simulation.csv'} and {png}" in out


def test_check_says_whether_the_model_s_results_can_be_proved(capsys, tmp_path):
    code, out, err = run(capsys, "check", CONFIGS / "holtrop_example.yaml")
    assert code == EXIT_OK, err
    assert "proof: the curve is certified and the memberships piecewise linear" in out
    cfg = tmp_path / "gauss.yaml"
    cfg.write_text(
        "name: g\nresistance: {law: power, coefficient: 20.0, exponent: 2.0}\n"
        "mass: 1000.0\nspeed_range: [0.0, 10.0]\ntolerance: 0.2\nregimes:\n"
        "  - {name: slow, membership: {shape: gaussmf, params: [0.0, 3.0]}}\n"
        "  - {name: fast, membership: {shape: gaussmf, params: [10.0, 3.0]}}\n")
    code, out, err = run(capsys, "check", cfg)
    assert code == EXIT_OK, err
    assert ("proof: no result of this model is proved (result.rigorous is False): "
            "memberships other than trimf/trapmf") in out


def test_simulate_says_whether_each_result_is_proved(capsys, tmp_path):
    # a new user's review: gaussmf bounds printed "enclosed yes" like proved ones, and
    # only the API's result.rigour said that the margin was not proved
    def proved_column(out):
        lines = out.splitlines()
        at = next(i for i, line in enumerate(lines) if line.startswith("manoeuvre"))
        start = lines[at].index("proved")
        rows = lines[at + 2:]
        rows = rows[:next((i for i, r in enumerate(rows) if not r.strip()
                           or r.startswith(("not proved", "wrote", "a bound"))), len(rows))]
        return {row.split("  ")[0]: row[start:start + 6].strip() for row in rows}

    code, out, err = run(capsys, "simulate", PAPER, "-o", tmp_path / "a", "--steps", "101")
    assert code == EXIT_OK, err
    assert proved_column(out) == {"acceleration": "yes", "regime steps": "yes",
                                  "slow down": "yes"}
    assert "not proved" not in out
    cfg = tmp_path / "gauss.yaml"
    cfg.write_text(
        "name: g\nresistance: {law: power, coefficient: 20.0, exponent: 2.0}\n"
        "mass: 1000.0\nspeed_range: [0.0, 10.0]\ntolerance: 0.2\nregimes:\n"
        "  - {name: slow, membership: {shape: gaussmf, params: [0.0, 3.0]}}\n"
        "  - {name: fast, membership: {shape: gaussmf, params: [10.0, 3.0]}}\n"
        "manoeuvres:\n"
        "  - {name: a, thrust: [500.0], times: [0.0], u0: 0.0, duration: 100.0}\n"
        "  - {name: b, thrust: [800.0], times: [0.0], u0: 2.0, duration: 100.0}\n")
    code, out, err = run(capsys, "simulate", cfg, "-o", tmp_path / "b", "--steps", "51")
    assert code == EXIT_OK, err
    assert proved_column(out) == {"a": "no", "b": "no"}
    assert "not proved for a, b: memberships other than trimf/trapmf" in out, out


def test_simulate_without_an_exact_speed_warns_and_reports_the_bounds(capsys, tmp_path,
                                                                      monkeypatch):
    # a new user's review: a reference that cannot finish hung the command; now it
    # warns, leaves the exact column empty and reports the bounds
    import fuzzyship.simulate as sim

    monkeypatch.setattr(sim, "REFERENCE_CALLS", 20)
    monkeypatch.setattr(sim, "REFERENCE_CALLS_PER_OUTPUT", 0)
    out_dir = tmp_path / "sim"
    code, out, err = run(capsys, "simulate", PAPER, "-o", out_dir, "--steps", "21")
    assert code == EXIT_OK, err
    assert ("warning: acceleration: no exact speed, the bounds are reported without it: the "
            "exact reference") in err and "reference=True" not in err
    with (out_dir / "simulation.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert rows and all(r["exact_m_s"] == "" for r in rows)
    assert all(float(r["lower_m_s"]) <= float(r["upper_m_s"]) for r in rows)
    line = next(x for x in out.splitlines() if x.startswith("acceleration"))
    assert line.split()[2:4] == ["-", "-"]  # no error, no enclosure check without it


def test_simulate_one_manoeuvre_from_the_config(capsys, tmp_path):
    path = write(tmp_path, SMALL)
    code, out, err = run(capsys, "simulate", path, "-o", tmp_path / "s", "-m", "push",
                         "--steps", "51")
    assert code == EXIT_OK, err
    assert any(line.startswith("push ") for line in out.splitlines())


def test_simulate_a_programme_given_on_the_command_line(capsys, tmp_path):
    code, out, err = run(capsys, "simulate", CONFIGS / "container_ship.yaml", "-o",
                         tmp_path / "c", "--rpm", "70", "120", "--times", "0", "100",
                         "--u0", "5", "--duration", "800", "--steps", "81")
    assert code == EXIT_OK, err
    row = next(line for line in out.splitlines() if line.startswith("command line"))
    assert " yes " in row
    with (tmp_path / "c" / "simulation.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 81 and float(rows[-1]["t_s"]) == 800.0
    # the programme reached 120 rpm: the ship ends near its 120 rpm speed, 12.57 m/s
    assert abs(float(rows[-1]["exact_m_s"]) - 12.57) < 0.05


@pytest.mark.parametrize("argv, message", [
    (["--thrust", "1e5", "--duration", "0"], "--duration must be finite and > 0 [s], got 0.0"),
    (["--thrust", "1e5", "--duration", "inf"], "--duration must be finite and > 0 [s], got inf"),
    (["--thrust", "nan", "--duration", "5"], "--times and --thrust must be finite numbers"),
    (["--thrust", "1", "2", "--times", "0", "50", "--duration", "10"],
     "--times 50 s is after the end, --duration 10 s; it would never act"),
    (["--thrust", "1", "2", "3", "--times", "0", "5", "4", "--duration", "9"],
     "Programme times must not decrease (a repeated time is a jump), got 5.0 then 4.0 s"),
    (["--rpm", "60", "--times", "-1", "--duration", "9"], "--times must start at or after 0 s"),
    (["--thrust", "1e5", "2e5", "--u0", "1", "--duration", "9"],
     "--times needs one time [s] per --thrust value: got 1 times for 2 values"),
    (["--thrust", "1e5", "--rpm", "60", "--u0", "1", "--duration", "9"],
     "give either --thrust or --rpm, not both"),
    # a new user's report: without --thrust or --rpm these were silently ignored
    (["--duration", "100", "--u0", "5", "--times", "0", "50"],
     "--times, --u0 and --duration shape a programme given with --thrust or --rpm"),
    (["--u0", "5"], "--u0 shapes a programme given with --thrust or --rpm"),
])
def test_command_line_programme_errors_exit_2(capsys, tmp_path, argv, message):
    code, _, err = run(capsys, "simulate", CONFIGS / "container_ship.yaml", "-o",
                       tmp_path / "c", *argv)
    assert code == EXIT_INPUT
    assert message in err


def test_rpm_without_a_propeller_says_so_first(capsys, tmp_path):
    # a new user's review: the default --u0 was refused first, a number never typed
    code, _, err = run(capsys, "simulate", PAPER, "-o", tmp_path / "c", "--rpm", "100",
                       "--duration", "10")
    assert code == EXIT_INPUT
    assert_one_line_error(err, f"--rpm needs a propeller: section in {PAPER}")


def test_simulate_unknown_manoeuvre_and_bad_steps_exit_2(capsys, tmp_path):
    path = write(tmp_path, SMALL)
    code, _, err = run(capsys, "simulate", path, "-o", tmp_path / "s", "-m", "pull")
    assert code == EXIT_INPUT
    assert_one_line_error(err, "unknown manoeuvre(s) ['pull']; available: ['push']")
    code, _, err = run(capsys, "simulate", path, "--steps", "1")
    assert code == EXIT_INPUT
    assert_one_line_error(err, "--steps must be >= 2, got 1")


def test_simulate_exits_1_when_a_bound_leaves_the_range(capsys, tmp_path):
    data = dict(SMALL, manoeuvres=[{"name": "flat out", "thrust": [6000.0], "times": [0.0],
                                    "u0": 8.0, "duration": 30.0}])
    code, out, err = run(capsys, "simulate", write(tmp_path, data), "-o", tmp_path / "s",
                         "--steps", "51")
    assert code == EXIT_GUARANTEE
    assert "warning: flat out:" in err and "left the speed range" in err
    # in the command's words, not the Python API's (a new user's review)
    assert "result.exits" not in err and "(bounds_valid is 0 in the CSV from then on)" in err
    with (tmp_path / "s" / "simulation.csv").open() as fh:
        flags = [r["bounds_valid"] for r in csv.DictReader(fh)]
    assert flags[0] == "1" and flags[-1] == "0"
    row = next(line for line in out.splitlines() if line.startswith("flat out")).split()
    # the exact speed is inside the bounds wherever they hold, which is until the exit
    assert row[4:7] == ["yes", "until", "t"]


def test_progress_bar_goes_to_stderr_only_when_asked(capsys, tmp_path):
    path = write(tmp_path, SMALL)
    code, out, err = run(capsys, "simulate", path, "-o", tmp_path / "s", "--steps", "31",
                         "--progress")
    assert code == EXIT_OK
    assert "\rsimulating [" in err and "\r" not in out
    code, out, err = run(capsys, "simulate", path, "-o", tmp_path / "s", "--steps", "31",
                         "--force")
    assert err == ""


# --- tune -------------------------------------------------------------------------------------


def test_tune_writes_a_tuned_yaml_keeping_comments(capsys, tmp_path):
    source = CONFIGS / "container_ship.yaml"
    target = tmp_path / "tuned.yaml"
    # a gain below --min-gain: tuning cannot help, so nothing is written without --force
    code, out, err = run(capsys, "tune", source, "-o", target, "--min-gain", "0.5")
    assert code == EXIT_OK, err
    assert "verdict: tuning cannot help" in out
    assert f"nothing written to {target}" in out and "--force" in out
    assert not target.exists()
    code, out, err = run(capsys, "tune", source, "-o", target, "--force", "--min-gain", "0.5")
    assert code == EXIT_OK, err
    assert out.startswith("objective: resistance [N]")
    assert f"wrote {target}" in out
    text = target.read_text()
    for comment in ("# Son & Nomoto container ship", "# [kg] rigid-body mass",
                    "# K_T(J) = 0.527 - 0.455 J"):
        assert comment in text
    assert err == ""
    load_model(target)


def test_tune_speed_objective_with_progress(capsys, tmp_path):
    path = write(tmp_path, SMALL)
    target = tmp_path / "tuned.yaml"
    code, out, err = run(capsys, "tune", path, "-o", target, "--objective", "speed",
                         "--steps", "31", "--maxiter", "2", "--max-evaluations", "300",
                         "--progress")
    assert code == EXIT_OK, err
    assert "objective: speed [m/s]" in out and "\r" not in out
    assert "\rtuning [" in err
    text = target.read_text()
    assert text.startswith("# a small test ship")
    tuned = load_model(target)
    c, d = tuned.regimes[0].membership.params[2:]
    assert 3.0 <= c <= 5.5 and 5.5 <= d <= 8.0


def test_tune_refuses_to_overwrite_its_input_and_bad_options(capsys, tmp_path):
    path = write(tmp_path, SMALL)
    code, _, err = run(capsys, "tune", path, "-o", path)
    assert code == EXIT_INPUT
    assert_one_line_error(err, "is the input file")
    code, _, err = run(capsys, "tune", path, "-o", tmp_path / "t.yaml", "--maxiter", "0")
    assert code == EXIT_INPUT
    assert_one_line_error(err, "--maxiter must be an integer >= 1, got 0")
    code, _, err = run(capsys, "tune", path, "-o", tmp_path / "t.yaml", "--objective", "x")
    assert code == EXIT_INPUT and "invalid choice" in err


# --- paper ------------------------------------------------------------------------------------


def test_simulate_without_the_figure_function_still_writes_the_csv(capsys, tmp_path,
                                                                   monkeypatch):
    plot = pytest.importorskip("fuzzyship.plot")
    monkeypatch.delattr(plot, "save_simulation_figure", raising=False)
    code, out, err = run(capsys, "simulate", write(tmp_path, SMALL), "-o", tmp_path / "s",
                         "--steps", "31")
    assert code == EXIT_OK
    assert "warning: no figure written" in err
    assert (tmp_path / "s" / "simulation.csv").exists()
    assert not (tmp_path / "s" / "simulation.png").exists()


# --- montecarlo -------------------------------------------------------------------------------


MC_COLUMNS = ["scenario", "u0_m_s", "thrust_N", "final_nominal_m_s", "final_lower_m_s",
              "final_upper_m_s", "min_nominal_m_s", "min_lower_m_s", "min_upper_m_s",
              "max_nominal_m_s", "max_lower_m_s", "max_upper_m_s", "numerical_margin_m_s",
              "ok", "rigorous"]


def test_montecarlo_help_shows_the_defaults(capsys):
    code, out, _ = run(capsys, "montecarlo", "--help")
    assert code == EXIT_OK
    for text in ("--scenarios N", "--seed", "(default: 0)", "(default: 1000.0)",
                 "(default: 10000)", "--scheduler ADDRESS", "(default: run in this process)",
                 "--force", "fuzzyship[scale]"):
        assert text in out, text


def test_montecarlo_writes_one_row_per_scenario_and_a_histogram(capsys, tmp_path):
    path = write(tmp_path, SMALL)
    out_dir = tmp_path / "mc"
    code, out, err = run(capsys, "montecarlo", path, "-n", "40", "-o", out_dir, "--seed", "3",
                         "--duration", "30", "--chunk-size", "16", "--no-progress")
    assert code == EXIT_OK, err
    assert err == ""
    assert "small ship: 40 scenarios over 30 s" in out and "in this process" in out
    assert "final speed [m/s]" in out and "0 scenarios whose bounds left" in out
    with (out_dir / "montecarlo.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == MC_COLUMNS
    assert [int(r["scenario"]) for r in rows] == list(range(40))
    u0 = [float(r["u0_m_s"]) for r in rows]
    thrust = [float(r["thrust_N"]) for r in rows]
    assert all(0.0 <= u <= 5.0 for u in u0)  # the lower half of [0, 10] m/s
    assert all(0.0 <= f <= 50.0 * 9.0**2 for f in thrust)  # [0, R(0.9 * 10 m/s)]
    for r in rows:
        assert float(r["final_lower_m_s"]) <= float(r["final_nominal_m_s"]) \
            <= float(r["final_upper_m_s"])
        assert float(r["min_lower_m_s"]) <= float(r["max_upper_m_s"])
        assert r["ok"] == "1" and r["rigorous"] == "1"
    assert "note: the bounds' numerical margin" not in out  # constant thrusts: proved
    assert (out_dir / "montecarlo.png").stat().st_size > 1000
    # the same seed draws the same scenarios; --u0 fixes the start and keeps the thrusts
    code, _, err = run(capsys, "montecarlo", path, "-n", "40", "-o", out_dir, "--seed", "3",
                       "--duration", "30", "--u0", "2.5", "--force")
    assert code == EXIT_OK, err
    with (out_dir / "montecarlo.csv").open() as fh:
        again = list(csv.DictReader(fh))
    assert [float(r["thrust_N"]) for r in again] == thrust
    assert {r["u0_m_s"] for r in again} == {"2.5"}


def test_montecarlo_rate_leaves_out_the_engine_s_compile(capsys, tmp_path, monkeypatch):
    # a review: the first run's scenarios/s counted the engine's 20 s compile; a short
    # warm-up run of the same kernel now takes it, and the summary says when it compiled
    timed = []
    real = cli._warm_up

    def warm_up(*args):
        timed.append(args[3:])  # (scenarios of each run, duration)
        return real(*args)

    monkeypatch.setattr(cli, "_warm_up", warm_up)
    monkeypatch.setattr(cli, "_engine_is_cold", lambda *a, **k: True)  # the note shows
    code, out, err = run(capsys, "montecarlo", write(tmp_path, SMALL), "-n", "40", "-o",
                         tmp_path / "mc", "--duration", "30", "--chunk-size", "16")
    assert code == EXIT_OK, err
    # chunks of 16, 16 and 8: the parallel kernel and the serial one (a review: the
    # serial one compiled inside the timed run)
    big = engine.PARALLEL_BATCH_MIN  # 16: the smallest run of the parallel kernel
    assert timed == [((big, 1), 1.0)]
    assert [cli._warm_up_sizes(n, chunk) for n, chunk in
            ((3 * big, big), (40, big), (5, 10_000), (30, 1), (10_000, 10_000),
             (10_007, 10_000))] == [(big,), (big, 1), (1,), (1,), (big,), (big, 1)]
    assert re.search(r"small ship: 40 scenarios over 30 s in \d+\.\d\d s in this process "
                     r"\([\d,]+ scenarios/s\), after \d+\.\d s compiling the engine \(once "
                     r"per installation\), seed 0", out), out
    monkeypatch.setattr(cli, "_engine_is_cold", lambda *a, **k: False)
    code, out, _ = run(capsys, "montecarlo", write(tmp_path, SMALL), "-n", "5", "-o",
                       tmp_path / "mc", "--duration", "0.5", "--force")
    assert code == EXIT_OK and "compiling" not in out
    assert timed[-1] == ((1,), 0.5)


def test_montecarlo_refuses_an_existing_folder_without_force(capsys, tmp_path):
    path = write(tmp_path, SMALL)
    out_dir = tmp_path / "mc"
    out_dir.mkdir()
    code, _, err = run(capsys, "montecarlo", path, "-n", "5", "-o", out_dir)
    assert code == EXIT_INPUT
    assert_one_line_error(err, "fuzzyship montecarlo: error:", f"{out_dir} exists",
                          "--force")
    assert not (out_dir / "montecarlo.csv").exists()
    code, _, err = run(capsys, "montecarlo", path, "-n", "5", "-o", out_dir, "--force",
                       "--duration", "5")
    assert code == EXIT_OK, err


@pytest.mark.parametrize(("argv", "message"), [
    (["-n", "0"], "--scenarios must be >= 1, got 0"),
    (["-n", "5", "--chunk-size", "0"], "--chunk-size must be >= 1, got 0"),
    (["-n", "5", "--duration", "-1"], "--duration must be finite and > 0 [s], got -1.0"),
    (["-n", "5", "--u0", "12"], "--u0 12 m/s is outside the model's speed_range [0, 10] m/s"),
    (["-n", "5", "--u0", "nan"], "--u0 must be a finite speed, got nan"),
])
def test_montecarlo_bad_options_exit_2(capsys, tmp_path, argv, message):
    code, _, err = run(capsys, "montecarlo", write(tmp_path, SMALL), "-o", tmp_path / "mc",
                       *argv)
    assert code == EXIT_INPUT
    assert_one_line_error(err, "fuzzyship montecarlo: error:", message)


def test_montecarlo_exits_1_when_bounds_leave_the_range(capsys, tmp_path, monkeypatch):
    from fuzzyship import montecarlo

    real = montecarlo.draw_scenarios

    def too_strong(model, n, **kwargs):  # every third scenario pushes past 10 m/s
        drawn = real(model, n, **kwargs)
        drawn["thrust"][::3] = 50.0 * 12.0**2
        return drawn

    monkeypatch.setattr(montecarlo, "draw_scenarios", too_strong)
    code, out, err = run(capsys, "montecarlo", write(tmp_path, SMALL), "-n", "30", "-o",
                         tmp_path / "mc", "--duration", "200", "--chunk-size", "7")
    assert code == EXIT_GUARANTEE, err
    assert "10 scenarios whose bounds left the speed range" in out
    with (tmp_path / "mc" / "montecarlo.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    ok = [r["ok"] for r in rows]
    assert ok == ["0" if i % 3 == 0 else "1" for i in range(30)]
    # the statistics are the valid scenarios' (a user's review: the held ones, at the
    # range's end with a band of 1e-7, were counted with them)
    assert "final speed [m/s] (over the 20 scenarios whose bounds stayed in the range)" in out
    valid = [float(r["final_upper_m_s"]) for r in rows if r["ok"] == "1"]
    upper = next(line for line in out.splitlines() if line.startswith("upper "))
    assert float(upper.split()[-1]) == pytest.approx(max(valid), abs=1e-4)
    assert max(valid) < max(float(r["final_upper_m_s"]) for r in rows)


def test_montecarlo_too_large_for_memory_is_an_input_error(capsys, tmp_path, monkeypatch):
    # a user's review: -n 1000000000 was an "internal error: MemoryError ... report this"
    from fuzzyship import montecarlo

    def no_memory(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(montecarlo, "draw_scenarios", no_memory)
    code, _, err = run(capsys, "montecarlo", write(tmp_path, SMALL), "-n", "1000000000",
                       "-o", tmp_path / "mc")
    assert code == EXIT_INPUT
    assert_one_line_error(err, "--scenarios 1,000,000,000 needs more memory than this "
                               "machine has")


def test_montecarlo_draws_the_configs_intervals(capsys, tmp_path):
    path = CONFIGS / "container_ship_uncertain.yaml"
    model = load_model(path)
    code, out, err = run(capsys, "montecarlo", path, "-n", "60", "-o", tmp_path / "mc",
                         "--duration", "100")
    assert code == EXIT_OK, err
    with (tmp_path / "mc" / "montecarlo.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    for key, column in (("resistance_factor", "resistance_factor"), ("mass", "mass_kg"),
                        ("current", "current_m_s")):
        low, high = (float(x) for x in getattr(model.uncertainty, key))
        values = [float(r[column]) for r in rows]
        assert all(low <= v <= high for v in values), key
        assert len(set(values)) == 60  # one member per scenario
    # the propeller's intervals change nothing for a net thrust: not drawn, and said so
    assert model.uncertainty.wake_fraction is not None
    assert not {k for k in rows[0] if k.startswith(("wake_fraction", "thrust_deduction"))}
    assert ("note: the wake fraction and thrust deduction intervals act only on a thrust "
            "from a shaft speed; the input here is the net thrust, so they are not "
            "sampled") in out


def test_montecarlo_rpm_draws_shaft_speeds_and_the_propeller_s_intervals(capsys, tmp_path):
    # a review: the propeller's intervals of container_ship_uncertain.yaml could never be
    # sampled from the command line, which drew only net thrusts
    import numpy as np

    from fuzzyship.montecarlo import draw_scenarios, monte_carlo

    path = CONFIGS / "container_ship_uncertain.yaml"
    model = load_model(path)
    code, out, err = run(capsys, "montecarlo", path, "-n", "40", "-o", tmp_path / "mc",
                         "--duration", "200", "--rpm", "80", "140", "--seed", "4")
    assert code == EXIT_OK, err
    assert "not sampled" not in out
    with (tmp_path / "mc" / "montecarlo.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert "thrust_N" not in rows[0] and "shaft_speed_rev_s" not in rows[0]
    rpm = np.array([float(r["rpm"]) for r in rows])
    assert np.all((80.0 <= rpm) & (rpm <= 140.0)) and np.unique(rpm).size == 40
    for key in ("wake_fraction", "thrust_deduction"):
        low, high = getattr(model.uncertainty, key)
        values = np.array([float(r[key]) for r in rows])
        assert np.all((low <= values) & (values <= high)) and np.unique(values).size == 40
    # the rows are the API's run of the same draws, to the CSV's ten digits
    drawn = draw_scenarios(model, 40, seed=4, shaft_speed=(80.0 / 60.0, 140.0 / 60.0))
    np.testing.assert_allclose(rpm, 60.0 * drawn["shaft_speed"], rtol=1e-9)
    api = monte_carlo(model, [0.0, 200.0], **drawn, outputs="summary")
    for line in ("nominal", "lower", "upper"):
        np.testing.assert_allclose([float(r[f"final_{line}_m_s"]) for r in rows],
                        getattr(api.final, line), rtol=1e-9)
    # refused in the unit it was given in, before anything runs
    for argv, message in (
            (["--rpm", "170"], "--rpm 170 exceeds propeller.max_rpm = 160 rpm of"),
            (["--rpm", "120", "90"], "--rpm takes one shaft speed, or LOW HIGH with LOW <= "
                                     "HIGH [rev/min], finite; got 120.0 90.0"),
            (["--rpm", "1", "2", "3"], "--rpm takes one shaft speed")):
        code, _, err = run(capsys, "montecarlo", path, "-n", "4", "-o", tmp_path / "x",
                           *argv)
        assert code == EXIT_INPUT and message in err, err
    code, _, err = run(capsys, "montecarlo", CONFIGS / "cybership2.yaml", "-n", "4", "-o",
                       tmp_path / "x", "--rpm", "100")
    assert code == EXIT_INPUT and "--rpm needs a propeller: section in" in err


# --- fit (the container-ship records are in tests/test_trials.py) --------------------------

KNOT = 1852.0 / 3600.0
# SMALL in knots, tonnes and kN: R = 50 u^2 N is 50 KNOT^2 / 1000 kN/kn^2
SMALL_KNOTS = {
    **{k: v for k, v in SMALL.items() if k != "manoeuvres"},
    "units": {"speed": "knots", "mass": "tonnes", "force": "kN"},
    "mass": 1.0,
    "resistance": {"law": "power", "coefficient": 50.0 * KNOT**2 / 1000.0, "exponent": 2.0},
    "speed_range": [0.0, 19.0],
    "tolerance": 0.4,
    "regimes": [
        {"name": "slow", "membership": {"shape": "trapmf", "params": [0.0, 0.0, 8.0, 12.0]}},
        {"name": "fast", "membership": {"shape": "trapmf", "params": [8.0, 12.0, 19.0, 19.0]}},
    ],
}


def thrust_records(tmp_path, noise=0.01, seed=5):
    """Two thrust runs of R = 50 u^2 N, m = 1000 kg, logged in knots and kN."""
    import numpy as np

    from fuzzyship.curves import PowerLaw
    from fuzzyship.fit import TrialRun, simulate_run
    from fuzzyship.records import write_trial

    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 40.01, 0.5)
    paths = []
    for name, u0, thrust in (("push.csv", 0.5, np.minimum(t, 2.0) * 750.0),
                             ("coast.csv", 5.0, np.zeros_like(t))):
        clean = TrialRun(t, np.zeros_like(t), thrust=thrust)
        u = simulate_run(clean, PowerLaw(50.0, 2.0), 1000.0, u0=u0)
        run_ = TrialRun(t, u + rng.normal(0.0, noise, t.size), thrust=thrust, name=name)
        paths.append(write_trial(run_, tmp_path / name, units={"u": "kn", "thrust": "kN"}))
    return paths


def test_fit_polynomial_with_given_mass_in_the_files_units(capsys, tmp_path):
    import numpy as np

    source = write(tmp_path, SMALL_KNOTS, "knots.yaml")
    target = tmp_path / "fitted.yaml"
    # --mass is in the file's mass unit: 1 tonne; 1000 (kg meant) is a slip of units,
    # which made the fit's ODE stiff and ran it for minutes (a new user's review)
    code, _, err = run(capsys, "fit", *thrust_records(tmp_path), "--config", source,
                       "-o", target, "--law", "polynomial", "--degree", "2", "--mass", "1000")
    assert code == EXIT_INPUT and not target.exists()
    assert_one_line_error(err, "--mass 1000 tonnes is 1e+03 times the file's total mass 1 "
                          "tonnes (= 1000 kg) (mass + added_mass): check its units (--mass is "
                          "in the file's mass unit, tonnes)")
    code, out, err = run(capsys, "fit", *thrust_records(tmp_path), "--config", source,
                         "-o", target, "--law", "polynomial", "--degree", "2",
                         "--mass", "1")
    assert code == EXIT_OK, err
    assert "polynomial law fitted to 2 run(s), 162 samples, mass given (--mass)" in out
    # the table in the file's units, as the YAML is written (a units review)
    assert "c1 [kN/knots]" in out and "c2 [kN/knots^2]" in out
    c2 = next(line for line in out.splitlines() if line.startswith("c2 ["))
    assert float(c2.split()[2]) == pytest.approx(50.0 * KNOT**2 / 1000.0, rel=0.05)
    assert "RMS residual [knots]" in out and "added_mass 0 tonnes" in out
    assert "mass (total" not in out  # not a free parameter
    assert "push.csv" in out and "coast.csv" in out and "thrust" in out
    text = target.read_text()
    assert text.startswith("# a small test ship")
    assert "speed: knots" in text and "law: polynomial" in text
    fitted = load_model(target)
    assert fitted.total_mass == pytest.approx(1000.0, rel=1e-12)
    u = np.linspace(1.0, 5.0, 9)
    np.testing.assert_allclose(fitted.curve(u), 50.0 * u**2, rtol=0.02)


def test_fit_shows_progress_when_asked(capsys, tmp_path):
    source = write(tmp_path, SMALL_KNOTS, "knots.yaml")
    code, _, err = run(capsys, "fit", *thrust_records(tmp_path), "--config", source,
                       "-o", tmp_path / "fitted.yaml", "--law", "polynomial", "--degree", "2",
                       "--mass", "1", "--progress")
    assert code == EXIT_OK, err
    assert "\rfitting [" in err and "done after" in err


def test_fit_thrust_runs_do_not_need_a_propeller(capsys, tmp_path):
    source = write(tmp_path, SMALL_KNOTS, "knots.yaml")
    code, out, err = run(capsys, "fit", *thrust_records(tmp_path), "--config", source,
                         "-o", tmp_path / "fitted.yaml")
    assert code == EXIT_OK, err
    fitted = load_model(tmp_path / "fitted.yaml")
    assert fitted.curve.exponent == pytest.approx(2.0, abs=0.05)
    assert fitted.total_mass == pytest.approx(1000.0, rel=0.02)
    assert "verdict: success" in out


def test_fit_takes_the_log_s_noise_in_the_files_speed_unit(capsys, tmp_path):
    # for correlated noise, which the samples' second differences do not see
    source = write(tmp_path, SMALL_KNOTS, "knots.yaml")
    records = thrust_records(tmp_path)  # 0.01 m/s (0.019 knots) of white noise
    target = tmp_path / "fitted.yaml"
    code, out, err = run(capsys, "fit", *records, "--config", source, "-o", target,
                         "--noise", "0.02")
    assert code == EXIT_OK, err
    assert "accepted against the noise given (0.01 m/s)" in out  # 0.02 knots
    assert "(the message's speeds are in m/s)" in out
    # a twentieth of it (0.001 knots, 0.00051 m/s) leaves 19 times the given noise
    code, _, err = run(capsys, "fit", *records, "--config", source, "-o", target,
                       "--noise", "0.001", "--force")
    assert code == EXIT_INPUT
    assert_one_line_error(err, "times the noise given (0.00051 m/s; at most 5 is accepted)",
                          "nothing was written")
    code, _, err = run(capsys, "fit", *records, "--config", source, "-o", target,
                       "--noise", "-1", "--force")
    assert code == EXIT_INPUT
    assert_one_line_error(err, "--noise must be finite and > 0 (in the config's speed unit), "
                               "got -1.0")


def test_fit_beside_a_mass_interval_says_that_the_interval_rules(capsys, tmp_path):
    # a new user: the fitted mass was written, with no word that the file's
    # uncertainty mass interval replaces it in every simulation
    trials = sorted((CONFIGS.parent / "data" / "trials").glob("*.csv"))
    code, out, err = run(capsys, "fit", *trials, "--config",
                         CONFIGS / "container_ship_uncertain.yaml", "-o", tmp_path / "f.yaml")
    assert code == EXIT_OK, err
    assert ("has an uncertainty mass interval [2.1287e+07 kg, 2.35278e+07 kg], which "
            "replaces the mass in its simulations; the fitted total mass") in err
    assert "is inside it, and the interval is written unchanged: update it by hand" in err


def test_fit_that_does_not_identify_the_mass_writes_nothing(capsys, tmp_path):
    source = write(tmp_path, SMALL_KNOTS, "knots.yaml")
    coast = thrust_records(tmp_path)[1]  # a coast-down alone fixes only R/m
    code, _, err = run(capsys, "fit", coast, "--config", source, "-o", tmp_path / "f.yaml")
    assert code == EXIT_INPUT and not (tmp_path / "f.yaml").exists()
    assert_one_line_error(err, "fitting coast.csv", "mass cannot be fitted")


def test_fit_usage_errors_exit_2(capsys, tmp_path):
    code, _, err = run(capsys, "fit", "--config", PAPER, "-o", tmp_path / "f.yaml")
    assert code == EXIT_INPUT and "usage: fuzzyship fit" in err  # no RUN.csv
    code, _, err = run(capsys, "fit", "x.csv", "-o", tmp_path / "f.yaml")
    assert code == EXIT_INPUT and "--config" in err
    code, _, err = run(capsys, "fit", "x.csv", "--config", PAPER, "-o", tmp_path)
    assert code == EXIT_INPUT
    assert_one_line_error(err, f"-o {tmp_path} is a folder")


# --- issue 12: units on the output side ------------------------------------------------------


def read_csv(path):
    with path.open() as fh:
        return list(csv.DictReader(fh))


def test_check_reports_the_uncertainty_and_the_global_band_in_the_files_units(capsys,
                                                                             tmp_path):
    # a new user's review: these two lines alone were in SI in a knots file's report
    data = dict(SMALL_KNOTS, uncertainty={"mass": [0.9, 1.1], "current": [-1.0, 0.0]})
    code, out, err = run(capsys, "check", write(tmp_path, data, "knots.yaml"))
    assert code == EXIT_OK, err
    assert ("uncertainty: mass [0.9, 1.1] tonnes (= [900, 1100] kg), current [-1, 0] knots "
            f"(= [{-KNOT:.6g}, 0] m/s)") in out
    assert re.search(r"s = [\d.]+ kN/knots \(= [\d.]+ N s/m\) smallest slope", out)


def test_check_reports_in_the_files_units_with_si_beside(capsys, tmp_path):
    path = write(tmp_path, SMALL_KNOTS, "knots.yaml")
    model = load_model(path)
    code, out, err = run(capsys, "check", path)
    assert code == EXIT_OK, err
    c = 50.0 * KNOT**2 / 1000.0
    assert "total mass 1 tonnes (= 1000 kg)" in out
    assert "speed range [0, 19] knots (= [0, 9.77444] m/s)" in out
    assert "tolerance 0.4 knots (= 0.205778 m/s)" in out
    # the resistance law, with the coefficient in both units
    assert (f"resistance: power law R = c u|u|^(l-1): c = {c:.6g} kN/knots^2 (= 50 N s^2/m^2), "
            "l = 2") in out
    # the tables: file units, with the SI value in brackets beside them
    for header in ("params [knots]", "params [SI]", "interval [knots] (m/s)",
                   "slope [kN/knots] (N s/m)", "intercept of the lower line [kN] (N)",
                   "intercept of the nominal line [kN] (N)",
                   "intercept of the upper line [kN] (N)", "band [knots] (m/s)",
                   "band, model [knots] (m/s)"):
        assert header in out, header
    assert "lower [N]" not in out and "upper [N]" not in out
    assert f"worst rule band {model.worst_band / KNOT:.4g} knots (= {model.worst_band:.4g} m/s)" \
        in out
    rule0 = next(line for line in out.splitlines() if line.startswith("0 "))
    r = model.rules[0]
    assert f"{r.slope * KNOT / 1000.0:.6g} ({r.slope:.6g})" in rule0
    assert f"{r.lower_intercept / 1000.0:.6g} ({r.lower_intercept:.6g})" in rule0


def test_check_prints_r_of_u_so_a_wrong_coefficient_shows(capsys, tmp_path):
    """Issue 12, item 2: a hand-converted coefficient 20 % wrong went unnoticed."""
    right = write(tmp_path, SMALL_KNOTS, "right.yaml")
    wrong = write(tmp_path, {**SMALL_KNOTS, "resistance": {
        "law": "power", "coefficient": 1.2 * 50.0 * KNOT**2 / 1000.0, "exponent": 2.0}},
        "wrong.yaml")
    values = {}
    for path in (right, wrong):
        _, out, _ = run(capsys, "check", path)
        rows = [line for line in out.splitlines() if line.startswith("u = ")]
        assert len(rows) == 4  # 25, 50, 75 and 100 % of the top speed
        top = rows[-1]
        assert top.startswith("u = 19 knots (= 9.774 m/s)")
        kn, newton = top.split()[-2], top.split()[-1].strip("()")
        assert float(kn) * 1000.0 == pytest.approx(float(newton), rel=1e-5)
        values[path.stem] = float(newton)
    u = 19.0 * KNOT
    assert values["right"] == pytest.approx(50.0 * u**2, rel=1e-5)  # R = 50 u^2 N
    assert values["wrong"] == pytest.approx(1.2 * values["right"], rel=1e-5)


def test_check_si_file_shows_the_law_and_counts_in_the_singular(capsys):
    code, out, _ = run(capsys, "check", PAPER)
    assert code == EXIT_OK
    assert "1 regime, 1 rule (" in out and "1 rules" not in out and "1 regimes" not in out
    assert "resistance: power law R = c u|u|^(l-1): c = 1 N s^2/m^2, l = 2" in out
    assert "intercept of the lower line [N]" in out and "(= " not in out.splitlines()[1]
    _, out, _ = run(capsys, "check", CONFIGS / "cybership2.yaml")
    assert "resistance: polynomial R = sum_k c_k u|u|^(k-1): c1 = " in out


def test_simulate_writes_the_files_units(capsys, tmp_path):
    path = write(tmp_path, {**SMALL_KNOTS, "manoeuvres": [
        {"name": "push", "thrust": [1.5], "times": [0.0], "u0": 2.0, "duration": 30.0}]},
        "knots.yaml")
    code, out, err = run(capsys, "simulate", path, "-o", tmp_path / "s", "--steps", "31")
    assert code == EXIT_OK, err
    rows = read_csv(tmp_path / "s" / "simulation.csv")
    assert list(rows[0]) == ["manoeuvre", "t_s", "nominal_kn", "lower_kn", "upper_kn",
                             "exact_kn", "a_priori_band_kn", "net_thrust_kN", "rpm",
                             "bounds_valid"]
    assert float(rows[0]["nominal_kn"]) == pytest.approx(2.0, rel=1e-12)
    assert {r["net_thrust_kN"] for r in rows} == {"1.5"}
    model = load_model(path)
    import numpy as np

    t = np.array([float(r["t_s"]) for r in rows])
    res = model.simulate(1500.0, t, u0=2.0 * KNOT)
    np.testing.assert_allclose([float(r["nominal_kn"]) for r in rows], res.nominal / KNOT,
                               rtol=1e-8)
    assert "worst band [knots]" in out and "worst |nominal - exact| [knots]" in out
    assert "worst rule band 0.4 knots (= 0.2058 m/s)" in out


# --- issue 12: CLI edges -----------------------------------------------------------------------


def test_simulate_takes_a_true_step(capsys, tmp_path):
    """Issue 12, item 5: ``--times 0 10 10`` was refused; a repeated time is a jump."""
    code, out, err = run(capsys, "simulate", CONFIGS / "container_ship.yaml", "-o",
                         tmp_path / "c", "--times", "0", "100", "100", "--thrust", "1e5",
                         "1e5", "3e5", "--u0", "3", "--duration", "300", "--steps", "31")
    assert code == EXIT_OK, err
    rows = read_csv(tmp_path / "c" / "simulation.csv")
    thrust = {float(r["t_s"]): float(r["net_thrust_N"]) for r in rows}
    assert thrust[90.0] == 1e5 and thrust[100.0] == 3e5 and thrust[110.0] == 3e5
    # no ramp: the speed's slope jumps at 100 s (m du/dt = T - R, T up by 2e5 N)
    model = load_model(CONFIGS / "container_ship.yaml")
    exact = model.simulate(__import__("fuzzyship").Programme([0, 100, 100], [1e5, 1e5, 3e5]),
                           [float(r["t_s"]) for r in rows], u0=3.0, reference=True).reference
    got = [float(r["exact_m_s"]) for r in rows]
    assert max(abs(a - b) for a, b in zip(got, exact, strict=True)) < 1e-8


def test_simulate_accepts_negative_values_and_u0_defaults_to_zero(capsys, tmp_path):
    """Issue 12, item 5: ``--thrust -50e3`` was an argparse error; u0 had no default."""
    code, _, err = run(capsys, "simulate", CONFIGS / "container_ship.yaml", "-o",
                       tmp_path / "a", "--thrust", "-50e3", "-2.5e4", "--times", "0", "50",
                       "--u0", "5", "--duration", "100", "--steps", "11")
    assert code == EXIT_OK, err
    rows = read_csv(tmp_path / "a" / "simulation.csv")
    assert float(rows[0]["net_thrust_N"]) == -50e3 and float(rows[-1]["net_thrust_N"]) == -2.5e4
    assert float(rows[-1]["nominal_m_s"]) < 5.0  # braking
    code, _, err = run(capsys, "simulate", CONFIGS / "container_ship.yaml", "-o",
                       tmp_path / "b", "--thrust", "1e5", "--duration", "50", "--steps", "11")
    assert code == EXIT_OK, err
    assert float(read_csv(tmp_path / "b" / "simulation.csv")[0]["nominal_m_s"]) == 0.0
    # at rest under astern thrust the bounds leave the range at once: no statistics over
    # the start alone (a new user's review: "enclosed yes" over no sample at all)
    code, out, _ = run(capsys, "simulate", CONFIGS / "container_ship.yaml", "-o",
                       tmp_path / "c", "--thrust", "-50e3", "--duration", "50")
    assert code == EXIT_GUARANTEE
    row = next(line for line in out.splitlines() if line.startswith("command line"))
    assert row.split()[2:5] == ["-", "-", "-"], row
    assert "'-' where no sample after the start had both bounds in the range" in out


def test_simulate_rpm_programme_writes_rpm_and_net_thrust(capsys, tmp_path):
    import numpy as np

    code, _, err = run(capsys, "simulate", CONFIGS / "container_ship.yaml", "-o",
                       tmp_path / "c", "--rpm", "70", "120", "--times", "0", "100",
                       "--u0", "5", "--duration", "200", "--steps", "21")
    assert code == EXIT_OK, err
    rows = read_csv(tmp_path / "c" / "simulation.csv")
    rpm = np.array([float(r["rpm"]) for r in rows])
    t = np.array([float(r["t_s"]) for r in rows])
    np.testing.assert_allclose(rpm, np.interp(t, [0, 100], [70, 120]))
    model = load_model(CONFIGS / "container_ship.yaml")
    u = np.array([float(r["nominal_m_s"]) for r in rows])
    np.testing.assert_allclose([float(r["net_thrust_N"]) for r in rows],
                               model.propeller.net_thrust(u, rpm / 60.0), rtol=1e-8)
    assert "note: --rpm is in rev/min" not in err
    # rev/s given for rpm (a new user: 2.0 ran at 2 rpm without a word)
    code, _, err = run(capsys, "simulate", CONFIGS / "container_ship.yaml", "-o",
                       tmp_path / "d", "--rpm", "2.0", "--duration", "20", "--steps", "3")
    assert code == EXIT_OK, err
    assert ("note: --rpm is in rev/min: 2 rpm is 0.0333 rev/s; a shaft speed of 2 rev/s is "
            "--rpm 120") in err


@pytest.mark.parametrize("command", ["simulate", "paper", "tune"])
def test_an_existing_output_is_not_overwritten_without_force(capsys, tmp_path, command):
    path = write(tmp_path, SMALL)
    target = tmp_path / ("out.yaml" if command == "tune" else "out")
    if command == "tune":
        target.write_text("precious\n")
    else:
        target.mkdir()
        (target / "keep.txt").write_text("precious\n")
    argv = {"simulate": ["simulate", path, "--steps", "11"], "paper": ["paper"],
            "tune": ["tune", path, "--maxiter", "1"]}[command]
    code, out, err = run(capsys, *argv, "-o", target)
    assert code == EXIT_INPUT
    assert_one_line_error(err, f"fuzzyship {command}: error:", f"{target}", "exists",
                          "--force")
    assert out == ""
    if command == "tune":
        assert target.read_text() == "precious\n"
    code, out, err = run(capsys, *argv, "-o", target, "--force")
    assert code == EXIT_OK, err


def test_statistics_count_only_samples_where_the_bounds_hold(capsys, tmp_path):
    """Issue 12, item 5: after a bound left the range the worst error was taken over
    samples that are not guaranteed."""
    import numpy as np

    data = dict(SMALL, manoeuvres=[{"name": "flat out", "thrust": [6000.0], "times": [0.0],
                                    "u0": 8.0, "duration": 30.0}])
    path = write(tmp_path, data)
    code, out, _ = run(capsys, "simulate", path, "-o", tmp_path / "s", "--steps", "51")
    assert code == EXIT_GUARANTEE
    rows = read_csv(tmp_path / "s" / "simulation.csv")
    valid = np.array([r["bounds_valid"] == "1" for r in rows])
    assert valid[0] and not valid[-1]
    width = np.array([float(r["upper_m_s"]) - float(r["lower_m_s"]) for r in rows])
    error = np.array([abs(float(r["nominal_m_s"]) - float(r["exact_m_s"])) for r in rows])
    row = next(line for line in out.splitlines() if line.startswith("flat out")).split()
    assert float(row[2]) == pytest.approx(np.max(width[valid]), rel=1e-3)
    assert float(row[3]) == pytest.approx(np.max(error[valid]), rel=1e-3)
    assert row[4] == "yes" and row[5:7] == ["until", "t"]
    model = load_model(path)
    res = model.simulate(6000.0, [float(r["t_s"]) for r in rows], u0=8.0, on_exit="clip")
    first = min(e.time for e in res.exits if e.trajectory in ("lower", "upper"))
    assert row[8] == f"{first:.4g}"
    assert "taken only over the samples before it" in out


def test_every_option_help_shows_its_default(capsys):
    import argparse

    parser = cli.build_parser()
    commands = parser._subparsers._group_actions[0].choices
    for name, sub in commands.items():
        for action in sub._actions:
            if not action.option_strings or isinstance(action, argparse._HelpAction):
                continue
            text = action.help or ""
            assert "default" in text or "required" in text, (name, action.option_strings)
        _, out, _ = run(capsys, name, "--help")
        assert "%(default)" not in out and "(default: None)" not in out
    _, out, _ = run(capsys, "simulate", "--help")
    assert "(default: 801)" in out and "(default: 0.0)" in out
    _, out, _ = run(capsys, "tune", "--help")
    assert "(default: 20)" in out and "(default: resistance)" in out


def test_tune_progress_bar_closes_at_the_real_count(capsys, tmp_path):
    """Issue 12, item 5: the bar stopped at 3/20 when the optimiser finished early."""
    path = write(tmp_path, SMALL)
    code, out, err = run(capsys, "tune", path, "-o", tmp_path / "t.yaml", "--maxiter", "20",
                         "--progress", "--force")
    assert code == EXIT_OK, err
    import re

    last = err.rstrip("\n").split("\r")[-1]
    assert last.startswith("tuning [" + "#" * 30 + "] done after "), last
    done = re.search(r"done after (\d+) of at most 20 \((.+)\)$", last)
    assert done and 1 <= int(done.group(1)) < 20 and "converged" in done.group(2), last
    # every redraw before it counted up to that number, never beyond
    counts = [int(m) for m in re.findall(r"\] (\d+)/20", err)]
    assert counts == list(range(1, int(done.group(1)) + 1))


def test_tune_writes_rounded_numbers(capsys, tmp_path):
    path = write(tmp_path, SMALL)
    target = tmp_path / "t.yaml"
    code, out, err = run(capsys, "tune", path, "-o", target, "--force")
    assert code == EXIT_OK, err
    assert "significant digit" in out
    written = yaml.safe_load(target.read_text())["regimes"][0]["membership"]["params"]
    assert all(len(repr(float(x))) <= 8 for x in written), written
    code, out, err = run(capsys, "tune", path, "-o", target, "--force", "--no-round")
    assert code == EXIT_OK, err
    assert "significant digit" not in out


def test_paper_command_prints_and_writes_the_figures(capsys, tmp_path):
    code, out, err = run(capsys, "paper", "-o", tmp_path / "figs", "--variant", "exact")
    assert code == EXIT_OK, err
    assert "Table 2.4" in out and "variant='exact'" in out
    for name in ("fig_1_1.png", "fig_2_1.png"):
        assert (tmp_path / "figs" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"wrote {tmp_path / 'figs' / name}" in out


def test_simulate_command_line_errors_speak_the_files_units(capsys, tmp_path):
    """A --u0 outside the range and an --rpm above the propeller's limit are named as
    given, in the file's units and keys, not in the API's SI."""
    source = write(tmp_path, SMALL_KNOTS, "knots.yaml")
    code, _, err = run(capsys, "simulate", source, "--thrust", "0.5", "--u0", "40",
                       "--duration", "10", "-o", tmp_path / "s")
    assert code == EXIT_INPUT
    assert_one_line_error(err, "--u0 40 knots is outside the speed_range [0, 19] knots of",
                          "knots.yaml")
    code, _, err = run(capsys, "simulate", CONFIGS / "container_ship.yaml", "--rpm", "200",
                       "--duration", "100", "-o", tmp_path / "r")
    assert code == EXIT_INPUT
    assert_one_line_error(err, "--rpm 200 exceeds propeller.max_rpm = 160 rpm of",
                          "container_ship.yaml", "within +-160 rpm")
    assert not (tmp_path / "s").exists() and not (tmp_path / "r").exists()


def test_simulate_claims_no_a_priori_band_under_the_files_uncertainty(capsys, tmp_path):
    code, out, err = run(capsys, "simulate", CONFIGS / "container_ship_uncertain.yaml",
                         "--rpm", "120", "--duration", "100", "-o", tmp_path / "s")
    assert code == EXIT_OK, err
    assert "for the model alone, without the file's uncertainty" in out.splitlines()[0]
    with (tmp_path / "s" / "simulation.csv").open() as fh:
        bands = {r["a_priori_band_m_s"] for r in csv.DictReader(fh)}
    assert bands == {"nan"}  # the closed form does not hold for the family


def test_a_file_with_several_problems_gets_a_line_for_each(capsys, tmp_path):
    bad = dict(SMALL, mass=-1.0, tolerance=-0.2)
    code, _, err = run(capsys, "check", write(tmp_path, bad))
    assert code == EXIT_INPUT and "Traceback" not in err
    lines = err.strip().splitlines()
    assert lines[0].startswith("fuzzyship check: error: file ") and lines[0].endswith(
        "2 problems:")
    assert sorted(line.split(":")[0] for line in lines[1:]) == ["  - key 'mass'",
                                                                "  - key 'tolerance'"]


def test_simulate_rpm_at_the_limit_is_accepted_and_nan_u0_refused(capsys, tmp_path):
    """121.3 rpm -> rev/s -> rpm is 121.29999999999998: the check is made in rev/s, as the
    API makes it, so a shaft speed at max_rpm passes."""
    text = (CONFIGS / "container_ship.yaml").read_text().replace("max_rpm: 160.0",
                                                                  "max_rpm: 121.3")
    text = text.split("\nmanoeuvres:")[0] + "\n"  # its manoeuvres go up to 160 rpm
    assert "max_rpm: 121.3" in text and "manoeuvres" not in text
    path = tmp_path / "c.yaml"
    path.write_text(text)
    code, _, err = run(capsys, "simulate", path, "--rpm", "121.3", "--duration", "10",
                       "-o", tmp_path / "s")
    assert code == EXIT_OK, err
    code, _, err = run(capsys, "simulate", path, "--rpm", "100", "--u0", "nan",
                       "--duration", "10", "-o", tmp_path / "n")
    assert code == EXIT_INPUT
    assert_one_line_error(err, "--u0 must be a finite speed, got nan")


def test_montecarlo_answers_in_the_files_units(capsys, tmp_path):
    # a new user's report: --u0 was read in knots, but the table, the CSV and the
    # errors came back in m/s
    import numpy as np

    from fuzzyship.montecarlo import draw_scenarios, monte_carlo

    path = write(tmp_path, SMALL_KNOTS, "knots.yaml")
    code, out, err = run(capsys, "montecarlo", path, "-n", "6", "-o", tmp_path / "mc",
                         "--seed", "2", "--duration", "30", "--u0", "4", "--no-progress")
    assert code == EXIT_OK, err
    assert "final speed [knots]" in out and "knots; 0 scenarios" in out
    with (tmp_path / "mc" / "montecarlo.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert {"u0_kn", "thrust_kN", "final_nominal_kn", "numerical_margin_kn"} <= set(rows[0])
    assert all(float(r["u0_kn"]) == 4.0 for r in rows)
    # the same draw in Python, in SI, converted once
    model = load_model(path)
    drawn = draw_scenarios(model, 6, seed=2, u0=4.0 * KNOT)
    res = monte_carlo(model, np.array([0.0, 30.0]), **drawn, outputs="summary")
    np.testing.assert_allclose([float(r["final_nominal_kn"]) for r in rows],
                               res.final.nominal / KNOT, rtol=1e-9)
    np.testing.assert_allclose([float(r["thrust_kN"]) for r in rows], drawn["thrust"] / 1e3,
                               rtol=1e-9)
    # an out-of-range start is named in the unit it was given in
    code, _, err = run(capsys, "montecarlo", path, "-n", "6", "-o", tmp_path / "mc2",
                       "--u0", "40")
    assert code == EXIT_INPUT
    assert_one_line_error(err, "fuzzyship montecarlo: error:",
                          "--u0 40 knots is outside the model's speed_range [0, 19] knots")


def test_a_warning_is_one_line_once(capsys, tmp_path):
    # a new user's report: a Holtrop ship checked past Fn 0.45 printed the same warning
    # seven times, each with a source path inside the library
    text = (CONFIGS / "holtrop_example.yaml").read_text()
    data = yaml.safe_load(text)
    data["speed_range"] = [0.0, 25.0]
    data["regimes"][-1]["membership"]["params"][2:] = [25.0, 25.0]
    code, _, err = run(capsys, "check", write(tmp_path, data, "fast.yaml"))
    assert code == EXIT_OK, err
    lines = err.splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("fuzzyship check: warning: HoltropMennen: speeds above")
    assert ".py" not in lines[0]
    # the user's filters stay: -W error makes it an error (exit 2), -W ignore hides it
    import warnings

    for action, code_wanted, text in (("error", EXIT_INPUT, "raised as an error by -W"),
                                      ("ignore", EXIT_OK, None)):
        with warnings.catch_warnings():
            warnings.simplefilter(action)
            code, _, err = run(capsys, "check", tmp_path / "fast.yaml")
        assert code == code_wanted, err
        assert (text in err) if text else err == ""


def test_a_programme_without_duration_runs_as_long_as_the_longest_manoeuvre(capsys, tmp_path):
    # a new user's review: `simulate ... --rpm 120 -o out` was refused for want of
    # --duration; the file's manoeuvres say how long a run of this ship takes
    path = write(tmp_path, SMALL)
    code, _, err = run(capsys, "simulate", str(path), "--thrust", "1500", "-o",
                       str(tmp_path / "out"))
    assert code == EXIT_OK
    assert "note: no --duration: 30 s, the longest of the manoeuvres" in err
    with (tmp_path / "out" / "simulation.csv").open() as fh:
        assert float(list(csv.DictReader(fh))[-1]["t_s"]) == 30.0


@pytest.mark.filterwarnings("default::fuzzyship.errors.UnitsWarning")  # the CLI shows it
def test_check_asks_about_a_mass_in_the_wrong_unit(capsys, tmp_path):
    # a new user's review: the container ship's mass in kg under units: {mass: tonnes}
    # loaded as 2.2e10 kg without a word
    data = {**SMALL, "units": {"mass": "tonnes"}, "mass": 1e6}  # 1e6 kg meant, 1e9 kg read
    code, _, err = run(capsys, "check", write(tmp_path, data))
    assert code == EXIT_OK
    assert re.search(r"note: mass: the coasting length m u\^2/R\(u\) at u = 10 m/s is "
                     r"2e\+07 m, outside the 0.05 m to 100 km of model boats and ships .*: is "
                     r"a mass in kg given under units: \{mass: tonnes\} or the resistance in "
                     r"kN given as N\?", err), err
    _, _, err = run(capsys, "check", write(tmp_path, SMALL, "right.yaml"))
    assert "note:" not in err
    # tonnes written as kg on a full-size ship: it coasts 3.4 m, not 3.4 km, and its
    # drag at the top speed is 9 times its weight
    text = (CONFIGS / "container_ship.yaml").read_text()
    assert "mass: 21753716.0" in text
    slip = tmp_path / "slip.yaml"
    slip.write_text(text.replace("mass: 21753716.0", "mass: 21753.716").replace(
        "added_mass: 653697.0", "added_mass: 653.697"))
    code, out, err = run(capsys, "check", slip)
    assert code == EXIT_OK
    # the headline says there are questions (a new user missed the note among the tables)
    assert out.startswith(f"{slip}: OK; 2 questions about its units, on stderr - ")
    assert re.search(r"note: mass: the coasting length m u\^2/R\(u\) at u = 17 m/s is 3\.38 "
                     r"m, short for a vessel of 2\.175e\+04 kg .*: is a mass in tonnes given "
                     r"as kg\?", err), err
    assert re.search(r"note: resistance: R\(u\) at u = 17 m/s is 1\.917e\+06 N, 8\.99 times "
                     r"the ship's weight \(2\.133e\+05 N, the rigid-body mass times g\); no "
                     r"hull's drag comes near its weight .*: is a mass in tonnes given as kg\?",
                     err), err
    # the shipped configs, the paper's toy example among them (1.6 weights), say nothing
    for name in ("container_ship", "cybership2", "paper_example", "holtrop_example"):
        code, out, err = run(capsys, "check", CONFIGS / f"{name}.yaml")
        assert code == EXIT_OK and "note:" not in err, (name, err)
        assert out.startswith(f"{CONFIGS / f'{name}.yaml'}: OK - "), out
    # check asks once, in its notes; a command that runs the ship warns once, in one
    # line naming the file (a review: simulate ran the slipped ship without a word)
    code, _, err = run(capsys, "check", slip)
    assert err.count("times the ship's weight") == 1 and "warning:" not in err
    # tune asks once, about the file it read, not again about the one it wrote
    code, _, err = run(capsys, "tune", slip, "-o", tmp_path / "tuned.yaml", "--maxiter", "1")
    assert err.count("times the ship's weight") == 1, err
    code, _, err = run(capsys, "simulate", slip, "--thrust", "1e5", "--duration", "20",
                       "-o", tmp_path / "out")
    assert code == EXIT_OK
    warned = [line for line in err.splitlines() if "times the ship's weight" in line]
    assert warned == [next(line for line in warned
                           if line.startswith(f"fuzzyship simulate: warning: {slip}: "
                                              "resistance: R(u) at u = 17 m/s"))], err


def test_fit_refuses_bare_columns_beside_a_file_in_other_units(capsys, tmp_path):
    # a units review: runs logged in knots as 'u' and kN as 'thrust' beside a knots/kN
    # config were read as m/s and N, and the fit wrote the ship in the wrong units as a
    # success; a bare name is now refused there, and a fitted mass far from the file's
    # is refused before anything is written
    source = write(tmp_path, SMALL_KNOTS, "knots.yaml")
    runs = thrust_records(tmp_path)  # columns u_kn and thrust_kN
    bare = []
    for path in runs:
        bare.append(tmp_path / f"bare_{path.name}")
        bare[-1].write_text(path.read_text().replace("u_kn", "u"))
    code, _, err = run(capsys, "fit", *bare, "--config", source, "-o", tmp_path / "f.yaml")
    assert code == EXIT_INPUT and not (tmp_path / "f.yaml").exists()
    head, *lines = err.strip().splitlines()  # each file's problem, all at once
    assert head == f"fuzzyship fit: error: {len(bare)} problems in {len(bare)} files:", err
    assert [p.name in line for p, line in zip(bare, lines, strict=True)] == [True] * len(bare)
    for line in lines:
        assert ("column 'u'" in line and "has no unit in its name, and the config's unit is "
                "knots, not m/s: name it u_knots if it is in knots, or u_m/s if in m/s"
                in line), line
    # kN written under N by their names: the mass comes out 1000 times off, refused
    for path in runs:
        slipped = tmp_path / f"slip_{path.name}"
        slipped.write_text(path.read_text().replace("thrust_kN", "thrust_N"))
        bare.append(slipped)
    code, _, err = run(capsys, "fit", *bare[2:], "--config", source, "-o", tmp_path / "g.yaml")
    assert code == EXIT_INPUT and not (tmp_path / "g.yaml").exists()
    assert "times the file's 1 tonnes (= 1000 kg) (mass + added_mass), nothing was written: " \
           "check the units in the runs' column names" in err


def test_simulate_warns_of_exits_in_the_files_units(capsys, tmp_path):
    # a units review: a knots file's exit warnings spoke of m/s
    path = write(tmp_path, SMALL_KNOTS, "knots.yaml")
    code, _, err = run(capsys, "simulate", path, "--thrust", "100", "--duration", "30",
                       "-o", tmp_path / "out")
    assert code == EXIT_GUARANTEE
    assert "(through its end u = 19 knots)" in err
    assert "Speeds outside speed_range [0, 19] knots are not bounded" in err
    assert "m/s" not in err


def test_tune_verdict_in_the_files_units(capsys, tmp_path):
    # a units review: the verdict spoke of N and m/s under lines in kN and knots
    path = write(tmp_path, SMALL_KNOTS, "knots.yaml")
    code, out, err = run(capsys, "tune", path, "-o", tmp_path / "t.yaml", "--min-gain", "0.9")
    assert code == EXIT_OK, err
    verdict = next(line for line in out.splitlines() if line.startswith("verdict:"))
    assert re.search(r"the worst error, [\d.e+-]+ kN(,| at) (is at )?u = [\d.]+ knots", verdict)
    assert " N" not in verdict and "m/s" not in verdict
