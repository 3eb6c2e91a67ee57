"""The diagnostics scenarios (rotoramb.scenarios.sensitivity, .signatures), each checked against
an expectation that does not come from the scenario itself:

- the ISO 14839-3 sensitivity measured by a stepped sine at `I_exc` on a rigid rotor (a short thick
  cylinder with one radial AMB at its mass centre, so the axis is one mass m on one magnet pair)
  against the analytic discrete closed loop 1 / (1 + L(z)), L = -K(z) G(z): the zero-order-hold
  plant with the sensor lag (rigid.py's matrix exponential), the PD law with its one-sample delay;
- the fault signatures' 1x amplitude against a plain least-squares fit of the same run, and the
  doubled imbalance doubling it (linear at small amplitude, averaged amplifier);
- the command line's --faults/--speeds (signatures) and --speeds/--axes/--freqs/--set
  (sensitivity) against the same linear expectations.
"""

import csv
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from conftest import EXAMPLES, ROOT
from rotoramb.scenarios import run_scenario
from rotoramb.scenarios import sensitivity as sens
from rotoramb.scenarios.common import Context, Machine, dumps_toml
from rotoramb.scenarios.rigid import RigidLoop
from test_scenarios import rigid_machine


def one_bearing_rigid_machine() -> dict:
    """test_scenarios' rigid cylinder (80 mm x 190 mm, 7.5 kg, bending above 7 kHz) with a single
    radial AMB and its sensor at the mass centre: the axis sees the whole mass, no tilt."""
    raw = rigid_machine()
    xc = 0.19 / 2
    raw["name"] = "rigid-one-bearing"
    raw["radial_amb"] = [dict(raw["radial_amb"][0], name="centre", position=xc)]
    raw["sensor"] = [dict(raw["sensor"][0], name="centre_sensor", position=xc, bearing="centre")]
    return raw


def analytic_sensitivity(m: Machine, f: np.ndarray) -> np.ndarray:
    """1 / (1 + L(z)) at z = exp(i 2 pi f T2), L = -K(z) G(z): G the ZOH-discretised mass on the
    linearised magnet pair with the sensor lag (Y_k = Ys(t_k) for I*_k held over t_k..t_k+1),
    K(z) = z^-1 (A_pr + B_dif (1 - z^-1) / T2) (the output for t_k..t_k+1 uses Y_k-1)."""
    b = m.radial[0]
    Phi, Gam, C = RigidLoop.single(m.mass, b.magnet.ks, b.magnet.ki, b.T1).discretize(m.T2)
    out = []
    for fk in np.atleast_1d(f):
        z = np.exp(2j * math.pi * fk * m.T2)
        G = (C @ np.linalg.solve(z * np.eye(Phi.shape[0]) - Phi, Gam))[0, 0]
        K = (m.A_pr + m.B_dif * (1 - 1 / z) / m.T2) / z
        out.append(1.0 / (1.0 - K * G))
    return np.array(out)


def test_zones_follow_the_iso_limits():
    assert [sens.zone(x) for x in (1.5, 2.99, 3.0, 3.9, 4.5, 5.0, 8.0)] == ["A", "A", "B", "B", "C", "D", "D"]
    assert sens.db(3.0) == pytest.approx(9.54, abs=0.01) and sens.db(5.0) == pytest.approx(13.98, abs=0.01)


def test_stepped_sine_plan_puts_each_frequency_on_a_bin():
    for s in sens.plan([10.0, 47.3, 333.0, 1234.5], 1e-4):
        n = s["w1"] - s["w0"]
        assert s["f"] * n * 1e-4 == pytest.approx(s["cycles"], rel=1e-12)
        assert s["w0"] - s["start"] >= n


def test_sensitivity_of_a_rigid_rotor_matches_the_discrete_closed_loop(tmp_path):
    path = tmp_path / "rigid-one-bearing.toml"
    path.write_text(dumps_toml(one_bearing_rigid_machine()))
    m = Machine(path)
    ctx = Context(machine=path, out=tmp_path / "out", progress=False, fmu_dir=tmp_path / "fmus")
    freqs = [20.0, 60.0, 150.0, 400.0, 1000.0]
    # amplifier.bandwidth 1e6 rad/s: the averaged current loop is then ideal, as the analytic loop takes it.
    s = sens.run(ctx, speeds_rpm=[0.0], channels=["centre.y"], frequencies=freqs, parameters={"amplifier.bandwidth": 1e6})
    rows = list(csv.DictReader(open(tmp_path / "out" / "sensitivity.csv")))
    f = np.array([float(r["f_hz"]) for r in rows])
    measured = np.array([float(r["Gs_abs"]) for r in rows])
    expected = np.abs(analytic_sensitivity(m, f))
    assert np.allclose(f, freqs, rtol=0.02)
    assert np.all(np.abs(measured / expected - 1) < 0.05), list(zip(f, measured, expected))
    # The points span a real shape: above 2 near the closed-loop resonance, about 1 well above it.
    assert measured.max() > 2.0 and abs(measured[-1] - 1) < 0.05
    peak = s["peaks"][0]
    assert peak["zone"] == sens.zone(peak["peak"]) and peak["max_excitation_check"] < 1e-9
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["machine_zone"] == peak["zone"]
    assert (tmp_path / "out" / "sensitivity.png").stat().st_size > 1000
    assert (tmp_path / "out" / "sensitivity_peaks.csv").exists()


def test_signatures_1x_is_the_least_squares_amplitude_and_doubles_with_the_imbalance(tmp_path):
    out = tmp_path / "sig"
    s = run_scenario("signatures", machine=EXAMPLES["test-stand"], out=out, quick=True, progress=False,
                     faults={"healthy": {}, "imbalance x2": {"imbalance.scale": 2.0}})
    rows = {(r["fault"], r["amb"]): r for r in s["rows"]}
    win = s["steady_window"]
    assert win["exact"] and win["window"] == "rectangular"
    # An independent analysis of the healthy run: least squares y = a cos(phi) + b sin(phi)
    # + c cos(2 phi) + d sin(2 phi) + e over the same window (the spin angle as the reference).
    ts = np.load(out / s["files"]["timeseries"]["healthy"])
    t, phi = ts["time"], ts["spin.angle"]
    sel = (t >= win["t0_s"] - 1e-9) & (t < win["t1_s"] - 1e-9)
    assert sel.sum() == win["samples"]
    for amb in ("lower", "upper"):
        y = ts[f"{amb}.y.displacement"][sel]
        p = phi[sel]
        A = np.column_stack([np.cos(p), np.sin(p), np.cos(2 * p), np.sin(2 * p), np.ones_like(p)])
        coef, *_ = np.linalg.lstsq(A, y, rcond=None)
        amp_ls = math.hypot(coef[0], coef[1]) * 1e6
        assert rows[("healthy", amb)]["disp_1x_y_amp"] == pytest.approx(amp_ls, rel=1e-3), amb
        assert amp_ls > 1.0  # um: a real imbalance response
        ratio = rows[("imbalance x2", amb)]["disp_1x_y_amp"] / rows[("healthy", amb)]["disp_1x_y_amp"]
        assert ratio == pytest.approx(2.0, rel=0.02), amb
        # An imbalance response is a forward, near-circular orbit of an axisymmetric rotor.
        assert rows[("healthy", amb)]["whirl"] == "forward" and rows[("healthy", amb)]["ellipticity"] > 0.9
        assert rows[("healthy", amb)]["touchdowns"] == 0
    header = (out / "signatures.csv").read_text().splitlines()[0].split(",")
    assert {"fault", "amb", "disp_1x_y_amp", "disp_2x_z_phase_deg", "cur_1x_y_amp", "subsync_rms_y_um",
            "ellipticity", "whirl", "touchdowns"} <= set(header)


# --- the command line's fault, speed, axis and frequency options ----------------------------------
def scenario_cli(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "scenario"), *args, "--no-progress"],
                          capture_output=True, text=True, cwd=ROOT)


def test_signatures_cli_faults_and_speeds_scale_the_imbalance_response(tmp_path):
    """--faults and --speeds: three faults at two speeds, one table. The averaged-amplifier response
    is linear in the imbalance, so at each speed imbalance.scale = 2 doubles the 1x and a custom
    imbalance.scale = -1 gives the same amplitude turned by 180 degrees."""
    out = tmp_path / "sig"
    proc = scenario_cli("signatures", "--quick", "--out", str(out), "--faults", "healthy", "imbalance x2",
                        "turned: imbalance.scale=-1", "--speeds", "3000", "3600")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["speed_rpm"] == [3000.0, 3600.0] and list(s["faults"]) == ["healthy", "imbalance x2", "turned"]
    rows = {(r["fault"], r["speed_rpm"], r["amb"]): r for r in s["rows"]}
    assert len(rows) == 3 * 2 * 2
    for rpm in (3000.0, 3600.0):
        for amb in ("lower", "upper"):
            h, d, t = (rows[(f, rpm, amb)] for f in ("healthy", "imbalance x2", "turned"))
            assert d["disp_1x_y_amp"] / h["disp_1x_y_amp"] == pytest.approx(2.0, rel=0.02), (rpm, amb)
            assert t["disp_1x_y_amp"] == pytest.approx(h["disp_1x_y_amp"], rel=0.02), (rpm, amb)
            turn = (t["disp_1x_y_phase_deg"] - h["disp_1x_y_phase_deg"]) % 360
            assert turn == pytest.approx(180.0, abs=2.0), (rpm, amb)
    # The two speeds give different responses (the speed reached the FMU).
    assert rows[("healthy", 3000.0, "lower")]["disp_1x_y_amp"] != pytest.approx(rows[("healthy", 3600.0, "lower")]["disp_1x_y_amp"], rel=0.05)
    assert scenario_cli("signatures", "--quick", "--out", str(tmp_path / "bad"), "--faults", "no such fault").returncode == 2


def test_sensitivity_cli_axes_freqs_and_start_values_match_the_discrete_loop(tmp_path):
    """--speeds, --axes, --freqs and --set on the one-bearing rigid rotor: the measured |G_s| at
    the requested frequencies equals the analytic discrete closed loop (as in the Python test)."""
    path = tmp_path / "rigid-one-bearing.toml"
    path.write_text(dumps_toml(one_bearing_rigid_machine()))
    out = tmp_path / "sens"
    proc = scenario_cli("sensitivity", "--machine", str(path), "--out", str(out), "--speeds", "0", "--axes", "centre.y",
                        "--freqs", "60:400:2", "--set", "amplifier.bandwidth=1e6")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = list(csv.DictReader(open(out / "sensitivity.csv")))
    f = np.array([float(r["f_hz"]) for r in rows])
    assert [r["channel"] for r in rows] == ["centre.y", "centre.y"] and np.allclose(f, [60.0, 400.0], rtol=0.02)
    measured = np.array([float(r["Gs_abs"]) for r in rows])
    expected = np.abs(analytic_sensitivity(Machine(path), f))
    assert np.all(np.abs(measured / expected - 1) < 0.05), list(zip(f, measured, expected))
