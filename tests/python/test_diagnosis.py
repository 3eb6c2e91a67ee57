"""The diagnosis (rotoramb.diagnosis, scripts/diagnose), validated blind in its reduced form:

- the database: examples/campaigns/diagnosis-small.toml (the test stand at 3000, 3300, 3600 rpm;
  healthy, imbalance, sensor bias on two axes, a gain change, and of the newer kinds a rub, sensor
  noise, a lost coil, lost samples, jitter and a sensor drift, with the controller's probe on
  lower.z), 72 cases on a LocalCluster of 2;
- the test set: 30 cases the database never saw, each on its own machine variant (a new imbalance
  distribution, support stiffness c_n +-10%, magnet L0 +-5%, sensor T1 +-20%), at a speed off the
  grid by up to 2%, severities between the database's levels, 0.5 um RMS sensor noise through the
  rotor FMU's own noise parameter on every axis (so it reaches I* through the loop), drawn with a
  seed the database does not use;
- the issue's targets, asserted on that set: fault kind and location right in >= 90% of the fault
  cases, severity within one database level in >= 80%, healthy called healthy in >= 95%;
- a fault the database does not hold (an axis failure) gets "no hypothesis fits", not a wrong
  name with confidence;
- the command line: --json (hypotheses best first, scores a distribution), --out (PNG and HTML),
  and bad input refused with exit code 2 and the column named;
- the chi-square quantile against the tables; the severity fitted between two levels and the
  speed interpolation exact for templates linear in them (phases across the +-180 deg cut).
"""

import json
import math
import subprocess
import sys
import tomllib
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from conftest import ROOT, exported
from rotoramb.campaign import load_spec, tasks
from rotoramb.campaign.spec import expand
from rotoramb.diagnosis import Database, diagnose_recording
from rotoramb import features
from rotoramb.recording import Recording, read_recording, write_recording
from rotoramb.validation import NOISE_RMS, noise_parameters, validate_blind

SPEC = ROOT / "examples" / "campaigns" / "diagnosis-small.toml"
DIAGNOSE = ROOT / "scripts" / "diagnose"
SEED = 4242
CASES = 30


@pytest.fixture(scope="module")
def validation(tmp_path_factory):
    exported("test-stand")
    out = tmp_path_factory.mktemp("diagnosis")
    summary = validate_blind([SPEC], [CASES], SEED, out, workers=2, progress=False)
    return out, summary


def test_blind_reduced_validation_meets_the_targets(validation):
    out, s = validation
    db = s["databases"]["diagnosis-small"]
    assert (db["cases"], db["ok"]) == (72, 72)
    r = s["result"]
    assert r["cases"] == CASES and r["healthy_cases"] >= 3 and r["fault_cases"] >= 15
    rows = pd.read_csv(out / "results.csv")
    assert {"rub", "sensor_noise", "coil_lost", "lost_samples"} & set(rows["kind"]), rows["kind"].tolist()
    # The test set is what it claims: speeds off the grid, severities between the levels.
    grid = np.array([3000.0, 3300.0, 3600.0])
    off = np.min(np.abs(rows["speed_rpm"].to_numpy()[:, None] / grid[None, :] - 1.0), axis=1)
    assert off.max() <= 0.02 and np.median(off) > 0.002
    sev = rows[rows["kind"].isin(["imbalance", "sensor_bias"])]["severity"]
    assert not sev.isin([1.5, 2.0, 3.0, 4.0, 10e-6, 20e-6, 40e-6]).any()
    wrong = rows[~rows["kind_location_ok"]][["fault", "target", "severity", "called_fault", "called_target", "chi2"]]
    assert r["kind_location_right"] >= 0.90, wrong.to_string()
    assert r["severity_within_one_level"] >= 0.80, rows[rows["severity_ok"] == False].to_string()  # noqa: E712
    assert r["healthy_called_healthy"] >= 0.95, wrong.to_string()
    assert (out / "confusion.png").stat().st_size > 5000
    assert "| true \\ called |" in (out / "confusion.md").read_text()


def test_the_blind_noise_goes_through_the_loop(validation):
    # White noise of RMS s on Y_s gives 2 s / sqrt(N) per DFT line over a window of N samples
    # (rotoramb.features.line_noise); through the loop it reaches I*, which in the database's
    # noise-free cases holds next to none.
    out, _ = validation
    rows = pd.read_csv(out / "results.csv")
    db = Database.load(out / "db" / "diagnosis-small")
    quiet = db.table.loc[db.table["kind"] == "healthy", "lower.y.I_noise_A"].max()
    for path in rows.loc[rows["kind"] == "healthy", "recording"]:
        rec = read_recording(path)
        measured, window = features.extract(rec.time, rec.channels, {"lower": None, "upper": None}, db.probes)
        expected = 2 * NOISE_RMS * 1e6 / math.sqrt(window.end - window.start)
        for ax in ("lower.y", "lower.z", "upper.y", "upper.z"):
            assert measured[f"{ax}.Ys_noise_um"] == pytest.approx(expected, rel=0.15), (path, ax)
            assert measured[f"{ax}.I_noise_A"] > 100 * quiet


def recording_of(fault: dict | None, speed: float, tmp, name: str):
    """A recording of the nominal test stand with one fault (database settings) and the blind
    test's sensor noise through the rotor FMU's own parameters."""
    fm = exported("test-stand")
    spec = load_spec(SPEC)
    noise = noise_parameters(tomllib.loads(spec.machine.read_text()), np.random.default_rng(99))
    settings = replace(spec.settings, parameters={**spec.settings.parameters, **noise})
    one = replace(spec, settings=settings, speeds_rpm=(speed,), faults=(fault,) if fault else ())
    case = expand(one, (fm.rotor, fm.amb)).cases[-1]
    res = tasks.run_case_from_start(case, (fm.rotor, fm.amb), spec.machine.read_text(), keep_recording=True)
    rec = res["recording"]
    t = rec.pop("time")
    return write_recording(tmp / name, t, rec), Recording(t, rec, name)


def test_a_fault_the_database_does_not_hold_fits_no_hypothesis(validation, tmp_path):
    out, _ = validation
    db = Database.load(out / "db" / "diagnosis-small")
    _, rec = recording_of({"kind": "axis_failure", "targets": ["lower.z"]}, 3150.0, tmp_path, "axis.parquet")
    d, _ = diagnose_recording(rec, db)
    assert not d.fits and d.closest["chi2"] > 10 * d.chi2_threshold
    assert d.to_json()["hypotheses"] == [] and d.to_json()["verdict"] == "no hypothesis fits"


def run_cli(*args):
    return subprocess.run([sys.executable, str(DIAGNOSE), *map(str, args)], capture_output=True, text=True, timeout=300)


def test_command_line_json_and_report(validation, tmp_path):
    out, _ = validation
    path, _ = recording_of({"kind": "sensor_bias", "targets": ["upper.z"], "severity": [30e-6]}, 3450.0, tmp_path, "bias.csv")
    p = run_cli(path, "--db", out / "db" / "diagnosis-small", "--json", "--out", tmp_path / "report")
    assert p.returncode == 0, p.stderr
    hyps = json.loads(p.stdout)["hypotheses"]
    assert set(hyps[0]) == {"fault", "target", "severity", "score"}
    assert (hyps[0]["fault"], hyps[0]["target"]) == ("sensor_bias", "upper.z")
    assert 20e-6 <= hyps[0]["severity"] <= 40e-6
    scores = [h["score"] for h in hyps]
    assert scores == sorted(scores, reverse=True) and math.isclose(sum(scores), 1.0, rel_tol=1e-9)
    page = (tmp_path / "report" / "diagnosis.html").read_text()
    assert "data:image/png;base64," in page and "sensor_bias" in page
    assert (tmp_path / "report" / "features.png").stat().st_size > 5000


def test_command_line_refuses_bad_input_naming_the_column(validation, tmp_path):
    out, _ = validation
    path, rec = recording_of(None, 3300.0, tmp_path, "healthy.csv")
    df = pd.read_csv(path)
    db = out / "db" / "diagnosis-small"
    cases = {
        "no_time.csv": (df.drop(columns=["time"]), "no `time` column"),
        "nan.csv": (df.assign(**{"lower.y.Ys": df["lower.y.Ys"].where(df.index != 5)}), "`lower.y.Ys` has 1 values that are not finite"),
        "other.csv": (df.rename(columns={"upper.z.Ys": "AMB4.z.Ys"}), "`AMB4.z.Ys` is not a channel of machine 'test-stand'"),
        "slow.csv": (df.iloc[::40], "too low for the 3x line"),
        "short.csv": (df.iloc[:300], "at least 4"),
    }
    for name, (frame, message) in cases.items():
        frame.to_csv(tmp_path / name, index=False)
        p = run_cli(tmp_path / name, "--db", db)
        assert p.returncode == 2 and message in p.stderr, (name, p.stderr)


@pytest.mark.parametrize("df, tabulated", [(10, 29.588), (50, 86.661), (100, 149.449)])
def test_chi2_quantile_against_the_tables(df, tabulated):
    # The 0.999 quantiles of Abramowitz and Stegun's Table 26.8; Wilson-Hilferty within the 1% its
    # docstring states (0.6% at 10 degrees of freedom, less above).
    from rotoramb.diagnosis import chi2_quantile

    assert chi2_quantile(0.999, df) == pytest.approx(tabulated, rel=1e-2)


def test_severity_between_levels_and_speed_interpolation_are_exact_for_linear_templates():
    from rotoramb.diagnosis import _best_on_segments, _interpolate

    phase = np.array([False, False, True])
    levels = [(1.0, np.array([0.0, 0.0, 170.0])), (4.0, np.array([3.0, 6.0, -170.0]))]
    x = np.array([1.5, 3.0, 180.0])  # the midpoint, the phase across the +-180 deg cut
    got = list(_best_on_segments(levels, x, np.ones(3), phase))
    sev, mu, chi2 = min(got, key=lambda g: g[2])
    assert sev == pytest.approx(2.0, rel=1e-12) and chi2 == pytest.approx(0.0, abs=1e-20)
    # Never across the no-fault value: levels 0.8 and 1.25 of a gain factor give only the levels.
    straddle = [(0.8, np.zeros(3)), (1.25, np.array([3.0, 6.0, 0.0]))]
    assert [g[0] for g in _best_on_segments(straddle, x, np.ones(3), phase, neutral=1.0)] == [0.8, 1.25]
    rows = np.array([[0.0, 10.0, 170.0], [10.0, 30.0, -170.0]])
    mu = _interpolate(np.array([1000.0, 2000.0]), rows, 1250.0, phase)
    assert mu[:2] == pytest.approx([2.5, 15.0]) and mu[2] == pytest.approx(175.0)
    assert _interpolate(np.array([1000.0, 2000.0]), rows, 2150.0, phase) is None  # beyond 5%


def test_a_small_fault_adds_its_effect_to_the_healthy_machines():
    # From the no-fault value the path blends the values of the log10 features, not the
    # logarithms: a residual at the healthy floor (log10 = -3) and a level's of 10 (log10 = 1),
    # a mean 0 and 4 (linear). At the fault's share w = 0.875 of the way to the level 0.4 (the
    # severity 0.35) the template holds log10(0.125e-3 + 0.875 x 10) and 3.5: a recording there
    # fits exactly; the straight line in log10 would put a residual of 10 at w = 1 only and
    # 0.0056 at w = 0.375.
    from rotoramb.diagnosis import NEUTRAL_REACH, _best_on_segments

    phase, logged = np.array([False, False]), np.array([True, False])
    levels = [(0.0, np.array([-3.0, 0.0])), (0.4, np.array([1.0, 4.0]))]
    w = 0.875
    x = np.array([math.log10((1 - w) * 1e-3 + w * 10.0), w * 4.0])
    got = list(_best_on_segments(levels, x, np.ones(2), phase, neutral=0.0, logged=logged))
    sev, mu, chi2 = min(got, key=lambda g: g[2])
    assert sev == pytest.approx(0.35, rel=1e-12) and chi2 == pytest.approx(0.0, abs=1e-24)
    # Within the reach only: a smaller fault (w = 0.3) is fitted at 1 - NEUTRAL_REACH of the way.
    small = np.array([math.log10(0.7e-3 + 0.3 * 10.0), 0.3 * 4.0])
    faulty = [g for g in _best_on_segments(levels, small, np.ones(2), phase, neutral=0.0, logged=logged) if g[0] != 0.0]
    assert min(g[0] for g in faulty) == pytest.approx((1 - NEUTRAL_REACH) * 0.4, rel=1e-12)


def test_a_dead_sensors_noise_gain_is_undefined_not_an_error():
    # A dead sensor reads 0: no noise on Y_s, none on I*; their ratio is no number, so the feature
    # leaves the space instead of stopping the diagnosis.
    from rotoramb.diagnosis import with_derived

    got = with_derived({"lower.y.Ys_noise_um": 0.0, "lower.y.I_noise_A": 0.0, "upper.y.Ys_noise_um": 0.02, "upper.y.I_noise_A": 0.001})
    assert math.isnan(got["lower.y.I_Ys_noise_gain"]) and got["upper.y.I_Ys_noise_gain"] == pytest.approx(0.05)


@pytest.mark.parametrize("alpha, hypotheses, tabulated", [(0.01, 1, 6.634897), (0.01, 10, 10.827566), (0.005, 50, 15.136705)])
def test_glr_threshold_is_the_one_degree_chi_square_quantile_with_bonferroni(alpha, hypotheses, tabulated):
    # The chi-square quantiles with one degree of freedom at 1 - alpha / hypotheses = 0.99, 0.999
    # and 0.9999 (tables of the chi-square distribution, to the 7 digits they print).
    from rotoramb.diagnosis import glr_threshold

    assert glr_threshold(alpha, hypotheses) == pytest.approx(tabulated, rel=1e-6)


def test_a_bistable_axis_is_matched_on_the_recordings_side():
    # A supply drop on lower.y without load along y: the database's rotor rests at +134 um at one
    # speed and -134 um at the next. Mirrored onto the recording's side (+), the y means and slopes
    # of both bearings flip on the case at -134 um and its y coils swap, the z ones and the
    # harmonics do not; under a
    # y load, or for a lost coil (one magnet pulls one way), nothing is mirrored.
    from types import SimpleNamespace

    from rotoramb.diagnosis import Classifier, Feature

    space = [Feature("lower.y.Ys_mean_um", "mean", "Ys", "lower"), Feature("lower.y.I_slope_A_s", "slope", "I", "lower"),
             Feature("upper.y.Ys_mean_um", "mean", "Ys", "upper"), Feature("lower.z.Ys_mean_um", "mean", "Ys", "lower"),
             Feature("lower.y.Ys_1x_amp_um", "amp1", "Ys", "lower"), Feature("lower.y.Icoil_plus_mean_A", "mean", "I", "lower"),
             Feature("lower.y.Icoil_minus_mean_A", "mean", "I", "lower")]
    X = np.array([[134.0, 0.2, 40.0, 1.0, 0.9, 0.3, 0.7], [-134.0, -0.2, -40.0, 1.0, 0.9, 0.7, 0.3], [0.5, 0.0, 0.1, 0.5, 0.8, 1.0, 1.0]])
    cases = pd.DataFrame(index=[0, 1])
    x = np.array([130.0, 0.1, 38.0, 1.0, 0.9, 0.3, 0.7])
    c = Classifier(SimpleNamespace(loads=["base.acceleration_y"]), None, None)
    params = {"kind": "supply_drop", "target": "lower.y", "base.acceleration_y": 0.0}
    got = c._mirrored(X, cases, params, space, x)
    # The mirrored case's coils swap: its + coil at 0.7 A is the recording's - coil.
    assert got[1].tolist() == [134.0, 0.2, 40.0, 1.0, 0.9, 0.3, 0.7] and got[0].tolist() == X[0].tolist()
    assert got[2].tolist() == X[2].tolist() and X[1, 0] == -134.0  # other rows and the input untouched
    assert c._mirrored(X, cases, {**params, "base.acceleration_y": 5.0}, space, x) is X
    assert c._mirrored(X, cases, {**params, "kind": "coil_lost"}, space, x) is X
