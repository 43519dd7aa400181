"""The committed speed-trial records of ``data/trials/`` and ``fuzzyship fit`` on them.

The records are synthetic runs of the container ship of ``configs/container_ship.yaml``
(coefficient 6632.8 N s^2/m^2, exponent 2, total mass 22 407 413 kg), made by
``data/trials/make_trials.py`` with 0.02 m/s Gaussian speed noise (seed 2026) and rpm
rounded to 1 rpm. The acceptance criterion of the fit: the coefficient within 2 %
(relative, a force), the exponent within 0.05 (absolute), the mass within 2 %, and
every 95 % interval covering the truth.
"""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fuzzyship as fs
from fuzzyship.cli import EXIT_INPUT, EXIT_OK, main
from fuzzyship.config import load, load_model
from fuzzyship.fit import fit_trial
from fuzzyship.records import read_trial, read_trials
from helpers import assert_one_line_error, run

ROOT = Path(__file__).resolve().parents[1]
TRIALS = ROOT / "data" / "trials"
CONFIGS = ROOT / "configs"
SHIP = CONFIGS / "container_ship.yaml"
FITTED = CONFIGS / "container_ship_fitted.yaml"
FILES = sorted(TRIALS.glob("*.csv"))

TRUE_COEFFICIENT = 6632.8  # [N s^2/m^2]
TRUE_EXPONENT = 2.0  # [-]
TRUE_MASS = 21753716.0 + 653697.0  # [kg] rigid-body + added mass
NOISE = 0.02  # [m/s]


def _generator():
    spec = importlib.util.spec_from_file_location("make_trials", TRIALS / "make_trials.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def make_trials():
    return _generator()


@pytest.fixture(scope="module")
def runs():
    return read_trials(FILES)


@pytest.fixture(scope="module")
def fit(runs):
    return fit_trial(runs, propeller=load_model(SHIP).propeller)






# -- the records ------------------------------------------------------------------


def test_the_records_are_there_with_their_units():
    names = [p.name for p in FILES]
    assert names == ["accelerate_120rpm.csv", "coast_down.csv", "crash_stop.csv",
                     "rpm_step_70_160.csv"]
    headers = {p.name: next(line for line in p.read_text().splitlines()
                            if not line.startswith("#")) for p in FILES}
    assert headers == {"accelerate_120rpm.csv": "t,u,rpm", "coast_down.csv": "t,u_kn,rpm",
                       "crash_stop.csv": "t,u_knots,rpm",
                       "rpm_step_70_160.csv": "t_s,u_m/s,rpm"}
    for p in FILES:
        text = p.read_text()
        assert "seed 2026" in text and "sd 0.02 m/s" in text and "make_trials.py" in text
        record = read_trial(p)
        assert record.uses_propeller
        rpm = record.shaft_speed * 60.0
        np.testing.assert_allclose(rpm, np.round(rpm), atol=1e-9, err_msg=f"{p.name}: rpm")
        np.testing.assert_allclose(np.diff(record.time), 2.0, err_msg=f"{p.name}: time step")
    # knots in the file, m/s in the record: the coast-down starts near 12.5 m/s (24.3 kn)
    assert abs(read_trial(TRIALS / "coast_down.csv").speed[0] - 12.5) < 0.1


def test_regenerating_gives_the_committed_records(make_trials, tmp_path):
    written = make_trials.write_trials(tmp_path)
    assert sorted(p.name for p in written) == [p.name for p in FILES]
    for new in written:
        old = TRIALS / new.name
        if new.read_text() == old.read_text():
            continue
        # another platform may integrate a few ulps apart: at most a logging step (0.001
        # of the file's speed unit) on a handful of cells
        a, b = read_trial(old), read_trial(new)
        np.testing.assert_array_equal(a.time, b.time)
        np.testing.assert_array_equal(a.shaft_speed, b.shaft_speed)
        diff = np.abs(a.speed - b.speed)
        assert diff.max() <= 1.01e-3, new.name
        assert np.count_nonzero(diff) <= 0.01 * diff.size, new.name


def test_the_noise_is_what_the_records_say(make_trials, runs):
    """Committed minus noise-free speeds: mean 0, standard deviation 0.02 m/s."""
    exact = make_trials.make_trials(noise=0.0)
    noise = np.concatenate([r.speed - exact[Path(r.name).name][0].speed for r in runs])
    assert noise.size == 1924
    assert abs(noise.mean()) < 3 * NOISE / np.sqrt(noise.size)
    np.testing.assert_allclose(noise.std(), NOISE, rtol=0.05)


# -- the fit (the acceptance criterion) -------------------------------------------


def test_the_fit_recovers_the_known_ship(fit):
    assert fit.success, fit.message
    p = fit.parameters
    np.testing.assert_allclose(p["coefficient"], TRUE_COEFFICIENT, rtol=0.02,
                               err_msg="coefficient")
    np.testing.assert_allclose(p["exponent"], TRUE_EXPONENT, atol=0.05, rtol=0,
                               err_msg="exponent")
    np.testing.assert_allclose(p["mass"], TRUE_MASS, rtol=0.02, err_msg="mass")
    for name, truth in (("coefficient", TRUE_COEFFICIENT), ("exponent", TRUE_EXPONENT),
                        ("mass", TRUE_MASS)):
        low, high = fit.confidence_intervals[name]
        assert low <= truth <= high, f"95 % interval of {name} {low, high} misses {truth}"
    # what is left is the noise, run by run
    np.testing.assert_allclose(fit.residual, NOISE, rtol=0.1)
    np.testing.assert_allclose(fit.run_residuals, NOISE, rtol=0.15)
    np.testing.assert_allclose(fit.initial_speeds, [0.0, 12.5, 12.5, 7.33], atol=0.02)


def test_the_committed_fitted_config_is_the_fit(fit):
    loaded = load(FITTED)
    curve = loaded.model.curve
    assert isinstance(curve, fs.PowerLaw)
    np.testing.assert_allclose([curve.coefficient, curve.exponent, loaded.model.total_mass],
                               [fit.curve.coefficient, fit.curve.exponent, fit.mass],
                               rtol=1e-6)
    # everything but the resistance and the mass is the container ship's
    ship = load_model(SHIP)
    assert loaded.model.added_mass == ship.added_mass
    assert loaded.model.propeller == ship.propeller
    assert [r.membership for r in loaded.model.regimes] == [r.membership
                                                             for r in ship.regimes]
    assert [m.name for m in loaded.manoeuvres] == [m.name for m in load(SHIP).manoeuvres]
    text = FITTED.read_text()
    assert "fuzzyship fit data/trials/*.csv" in text and "seed 2026" in text


# -- fuzzyship fit, end to end ----------------------------------------------------


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    """``fuzzyship fit`` on the records, from a copy of the container ship."""
    import contextlib
    import io

    folder = tmp_path_factory.mktemp("fit")
    source = folder / "ship.yaml"
    shutil.copy(SHIP, source)
    output, figure = folder / "fitted.yaml", folder / "fit.png"
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["fit", *map(str, FILES), "--config", str(source), "-o", str(output),
                     "--plot", str(figure)])
    return code, out.getvalue(), err.getvalue(), source, output, figure


def test_fit_command_writes_a_config_that_matches_the_fit(cli_run, fit):
    code, out, err, source, output, figure = cli_run
    assert code == EXIT_OK, err
    # one note: the family of the fit's region, outward-rounded, to paste (the runs
    # reach the ends of the speed range, so no extrapolation note)
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        "note: the model's bounds are those of the fitted curve and mass. For bounds on "
        "every ship the fit's 95 % region allows"), err
    from ruamel.yaml import YAML

    pasted = YAML(typ="safe").load(lines[0].split("add to the config, in its mass unit: ")[1])
    family = fit.uncertainty()
    for key in ("resistance_factor", "mass"):
        (lo, hi), (low, high) = pasted["uncertainty"][key], getattr(family, key)
        assert lo <= float(low) < float(high) <= hi and hi - lo < 1.001 * (high - low), key
    written = load(output).model
    # each number written to a hundredth of its standard error: within half of that
    errors = fit.standard_errors
    assert abs(written.curve.coefficient - fit.curve.coefficient) <= errors["coefficient"] / 200
    assert abs(written.curve.exponent - fit.curve.exponent) <= errors["exponent"] / 200
    assert abs(written.total_mass - fit.mass) <= errors["mass"] / 200
    assert written.added_mass == load_model(source).added_mass
    # the source's comments are kept, in the resistance block too (edited in place)
    text = output.read_text()
    for comment in ("# Son & Nomoto container ship (L = 175 m)", "# [kg] rigid-body mass",
                    "# [kg] surge added mass", "# K_T(J) = 0.527 - 0.455 J",
                    "# [m/s] largest speed band a rule may carry",
                    " = 0.5 rho L^2 |X'uu|"):
        assert comment in text
    # the coefficient's unit follows the fitted exponent, as written (it was N s^2/m^2)
    exponent = next(line.split(":")[1].split("#")[0].strip() for line in text.splitlines()
                    if line.strip().startswith("exponent:"))
    assert f"# [N/(m/s)^{exponent}] = 0.5 rho L^2 |X'uu|" in text
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and figure.stat().st_size > 10_000


def test_fit_command_prints_the_table_and_the_verdict(cli_run, fit):
    _, out, _, _, output, figure = cli_run
    lines = out.splitlines()
    header = next(line for line in lines if line.startswith("parameter [unit]"))
    assert "standard error" in header and "95 % interval" in header
    rows = {line.split(" [")[0]: line for line in lines}
    c_lo, c_hi = fit.confidence_intervals["coefficient"]
    assert (f"{fit.parameters['coefficient']:.6g}" in rows["coefficient"]
            and f"[{c_lo:.6g}, {c_hi:.6g}]" in rows["coefficient"])
    assert "coefficient [N (s/m)^l]" in out and "exponent [-]" in out
    assert "mass (total, added mass incl.) [kg]" in out
    for p, rms in zip(FILES, fit.run_residuals, strict=True):
        assert f"u0 {p.name} [m/s]" in out
        row = next(line for line in lines if line.startswith(p.name))
        assert row.split()[-1] == f"{rms:.4g}"
    assert "RMS residual [m/s]" in out
    verdict = [line for line in lines if line.startswith("verdict: ")]
    assert len(verdict) == 1 and verdict[0].startswith("verdict: success (")
    assert lines[-1] == f"wrote {output} and {figure}"


def test_fit_command_refuses_to_overwrite_without_force(capsys, cli_run):
    _, _, _, source, output, figure = cli_run
    before = output.read_text()
    code, out, err = run(capsys, "fit", *FILES, "--config", source, "-o", output)
    assert code == EXIT_INPUT and out == ""
    assert_one_line_error(err, "fuzzyship fit: error:", f"-o {output} exists",
                          "pass --force")
    assert output.read_text() == before
    fresh = output.parent / "other.yaml"
    code, _, err = run(capsys, "fit", *FILES, "--config", source, "-o", fresh,
                       "--plot", figure)
    assert code == EXIT_INPUT and not fresh.exists()
    assert_one_line_error(err, f"--plot {figure} exists", "--force")


def test_fit_command_overwrites_with_force(capsys, tmp_path):
    source = tmp_path / "ship.yaml"
    shutil.copy(SHIP, source)
    target = tmp_path / "fitted.yaml"
    target.write_text("old")
    code, _, err = run(capsys, "fit", *FILES[:2], "--config", source, "-o", target,
                       "--law", "quadratic", "--force")
    assert code == EXIT_OK, err
    curve = load_model(target).curve
    assert curve.exponent == 2.0
    np.testing.assert_allclose(curve.coefficient, TRUE_COEFFICIENT, rtol=0.02)


def test_fit_help_shows_every_default():
    out = subprocess.run([sys.executable, "-m", "fuzzyship", "fit", "--help"],
                         capture_output=True, text=True, check=True).stdout
    flat = " ".join(out.split())
    for default in ("(default: power)", "(default: none)", "(default: fitted)",
                    "(default: no figure)", "(default: refuse)"):
        assert default in flat, default
    for option in ("--config", "-o", "--law", "--degree", "--mass", "--plot", "--force"):
        assert option in out


# -- bad input: exit 2 and one line naming the file, column or value ---------------


def _record(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


GOOD_ROWS = "".join(f"{2.0 * k},{0.05 * k},{min(4 * k, 120)}\n" for k in range(30))


@pytest.mark.parametrize("name, text, needles", [
    ("nospeed.csv", "t,speed,rpm\n" + GOOD_ROWS,
     ["nospeed.csv", "missing column 'u'", "'speed'"]),
    ("back.csv", "t,u,rpm\n0,0,0\n2,0.1,4\n1,0.2,8\n4,0.3,12\n",
     ["back.csv", "column 't'", "line 4", "time 1.0 s does not increase on 2.0 s"]),
    ("short.csv", "t,u,rpm\n0,0,0\n2,0.1,4\n", ["short.csv", "has 2 data row(s)",
                                                "at least 3"]),
    ("text.csv", "t,u_kn,rpm\n0,0,0\n2,fast,4\n4,0.2,8\n",
     ["text.csv", "column 'u_kn'", "line 3", "'fast' is not a number"]),
    ("ms.csv", "t,u_ms,rpm\n0,0,0\n2,0.1,4\n4,0.2,8\n",
     ["ms.csv", "column 'u_ms'", "unknown unit 'ms'"]),
])
def test_bad_records_exit_2_naming_the_file_and_column(capsys, tmp_path, name, text, needles):
    path = _record(tmp_path, name, text)
    code, out, err = run(capsys, "fit", path, "--config", SHIP, "-o", tmp_path / "f.yaml")
    assert code == EXIT_INPUT and out == ""
    assert_one_line_error(err, "fuzzyship fit: error:", *needles)
    assert not (tmp_path / "f.yaml").exists()


def test_too_few_samples_in_all_runs_exits_2_naming_the_files(capsys, tmp_path):
    a = _record(tmp_path, "a.csv", "t,u,rpm\n0,0,0\n2,0.1,10\n4,0.2,20\n6,0.3,30\n")
    b = _record(tmp_path, "b.csv", "t,u,rpm\n0,1,40\n2,1.1,40\n4,1.2,40\n")
    code, _, err = run(capsys, "fit", a, b, "--config", SHIP, "-o", tmp_path / "f.yaml")
    assert code == EXIT_INPUT
    assert_one_line_error(err, "fitting a.csv, b.csv", "too few samples to fit",
                          "7 fitted speed sample(s) for 5 free parameter(s)", "at least 15")


@pytest.mark.parametrize("argv, needles", [
    (["--law", "cubic"], ["--law: unknown law 'cubic'", "allowed: power, quadratic, "
                                                        "polynomial"]),
    (["--law", "powr"], ["unknown law 'powr'", "did you mean 'power'"]),
    (["--law", "polynomial"], ["--law polynomial needs --degree K", "got None"]),
    (["--law", "polynomial", "--degree", "0"], ["needs --degree K", "got 0"]),
    (["--degree", "3"], ["--degree is only for --law polynomial", "--law power"]),
    (["--mass", "-5"], ["--mass must be finite and > 0 (in the file's mass unit), got -5.0"]),
])
def test_bad_options_exit_2_before_fitting(capsys, tmp_path, argv, needles):
    code, out, err = run(capsys, "fit", FILES[0], "--config", SHIP, "-o",
                         tmp_path / "f.yaml", *argv)
    assert code == EXIT_INPUT and out == ""
    assert_one_line_error(err, *needles)


def test_rpm_runs_need_the_configs_propeller(capsys, tmp_path):
    bare = tmp_path / "no_propeller.yaml"
    text = SHIP.read_text()
    bare.write_text(text[:text.index("propeller:")])  # its rpm manoeuvres go too
    code, _, err = run(capsys, "fit", FILES[0], "--config", bare, "-o", tmp_path / "f.yaml")
    assert code == EXIT_INPUT
    assert_one_line_error(err, "accelerate_120rpm.csv records rpm", str(bare),
                          "no propeller")


def test_missing_files_exit_2(capsys, tmp_path):
    code, _, err = run(capsys, "fit", tmp_path / "nowhere.csv", "--config", SHIP, "-o",
                       tmp_path / "f.yaml")
    assert code == EXIT_INPUT
    assert_one_line_error(err, "nowhere.csv", "file not found")
    code, _, err = run(capsys, "fit", FILES[0], "--config", tmp_path / "none.yaml", "-o",
                       tmp_path / "f.yaml")
    assert code == EXIT_INPUT
    assert_one_line_error(err, "none.yaml")
    code, _, err = run(capsys, "fit", FILES[0], "--config", SHIP, "-o",
                       tmp_path / "no" / "f.yaml")
    assert code == EXIT_INPUT
    assert_one_line_error(err, "does not exist")


def test_fit_command_notes_where_the_curve_is_extrapolated(capsys, tmp_path):
    # a naval architect's review: a run cut at 200 s (speeds to 6.7 m/s) fitted as a
    # success against the 0-17 m/s range, and the written curve was 13-22 % low at the
    # top, without a word
    from fuzzyship.fit import TrialRun
    from fuzzyship.records import write_trial

    whole = read_trial(TRIALS / "accelerate_120rpm.csv")
    keep = whole.time <= 200.0
    cut = TrialRun(whole.time[keep], whole.speed[keep], shaft_speed=whole.shaft_speed[keep],
                   name="cut")
    path = write_trial(cut, tmp_path / "cut.csv")
    code, _, err = run(capsys, "fit", path, "--config", SHIP, "-o", tmp_path / "f.yaml")
    assert code == EXIT_OK, err
    top = float(np.max(cut.speed))
    assert (f"note: the runs recorded speeds from {float(np.min(cut.speed)):.6g} m/s to "
            f"{top:.6g} m/s; from {top:.6g} m/s to 17 m/s of the speed range the fitted "
            "curve is extrapolated, and the model's bounds hold for that curve") in err, err
    # and the YAML records the speeds the curve was fitted at
    assert f"over 1 run(s) at {float(np.min(cut.speed)):.3g} to {top:.3g} m/s" in \
        (tmp_path / "f.yaml").read_text()


def test_every_bad_record_is_named_at_once(capsys, tmp_path):
    # a naval architect's review: with two bad files, fit named only the first
    a = _record(tmp_path, "a.csv", "t,speed,rpm\n" + GOOD_ROWS)
    b = _record(tmp_path, "b.csv", "t,u,rpm\n0,0,0\n2,x,4\n4,0.2,8\n6,y,9\n")
    code, out, err = run(capsys, "fit", a, b, "--config", SHIP, "-o", tmp_path / "f.yaml")
    assert code == EXIT_INPUT and out == ""
    lines = err.strip().splitlines()
    assert lines[0] == "fuzzyship fit: error: 3 problems in 2 files:", err
    assert "a.csv" in lines[1] and "missing column 'u'" in lines[1]
    assert [("b.csv" in x, "line" in x) for x in lines[2:]] == [(True, True)] * 2
    assert not (tmp_path / "f.yaml").exists()


def test_a_record_in_milliseconds_is_questioned(capsys, tmp_path):
    t = 2000.0 * np.arange(30)  # every 2 s, written in ms
    text = "t,u,rpm\n" + "".join(f"{x:g},{0.05 * k},{min(4 * k, 120)}\n"
                                  for k, x in enumerate(t))
    bare = _record(tmp_path, "bare.csv", text)
    with pytest.warns(fs.UnitsWarning, match=r"bare.csv'?: time spans 5\.8e\+04 s.*t_ms"):
        read_trial(bare)
    named = _record(tmp_path, "named.csv", text.replace("t,", "t_ms,", 1))
    np.testing.assert_allclose(read_trial(named).time, t / 1000)
