"""The measurable features (rotoramb.features) and the recording checks (rotoramb.recording),
against synthetic signals whose amplitudes, phases and frequencies are known exactly:

- harmonics of a sum of 1x, 2x, 3x lines, a DC offset and a sub-synchronous line on exact DFT
  bins (whole revolutions of whole samples): every amplitude, phase and the sub-synchronous line's
  order come back to rounding error;
- without a keyphasor (phi integrated from spin.speed) the absolute phases shift with the time
  origin, the relative phase of I* against Y_s does not;
- an orbit y = a cos phi, z = b sin phi has ellipticity b / a and whirls forward; with z = -b sin
  phi backward;
- touchdowns counted from a counter and from a contact flag with a known number of rising edges;
- white noise of RMS s gives a line noise of 2 s / sqrt(N), above 3.5x and, beside strong
  harmonics, around 2x and in the sub-synchronous band;
- a ramp beside whole-revolution harmonics: the mean's slope is the ramp's; over white noise it
  scatters by twice the noise per line over the window;
- the controller's parity residual: 0 up to rounding for the paper's PID of any gains, also
  updating every second recorded sample; for a jittered or lost sample, |b| sigma_d with b the
  PID's coefficients and sigma_d the input error per step; and the same for the controller FMU
  itself under its `fault.jitter`;
- bad recordings: each refused with an error naming the column.
"""

import math

import numpy as np
import pytest

from rotoramb import features as F
from rotoramb.recording import Layout, Recording, RecordingError, read_recording, validate, write_recording

F_ROT = 50.0  # Hz: 3000 rpm
H = 1e-4  # s: 200 samples per revolution
N_REV = 20
LAYOUT = Layout("demo", ("lower", "upper"), ("lower_retainer",))


def timebase(n_rev: int = N_REV, h: float = H, f_rot: float = F_ROT):
    n = int(round(n_rev / f_rot / h))
    t = 0.37 + h * np.arange(n)  # the recording need not start at 0
    return t, 2 * math.pi * f_rot * np.ones(n)


def line(t, amp, order, phase_deg, t0):
    """amp cos(order phi + phase), phi = 2 pi f_rot (t - t0)."""
    return amp * np.cos(order * 2 * math.pi * F_ROT * (t - t0) + math.radians(phase_deg))


def test_harmonics_dc_and_subsynchronous_line_on_exact_bins():
    t, w = timebase()
    sub_order = 0.35  # 7 cycles in 20 revolutions: an exact bin
    y = (3e-6 + line(t, 5e-6, 1, 30, t[0]) + line(t, 0.8e-6, 2, -60, t[0]) + line(t, 0.3e-6, 3, 120, t[0])
         + line(t, 1.5e-6, sub_order, 10, t[0]))
    i_star = line(t, 0.02, 1, 30 + 25, t[0]) + line(t, 0.004, 2, 0, t[0])
    icc_plus, icc_minus = 1.0 - i_star, 1.0 + i_star
    out, win = F.extract(t, {"lower.y.Ys": y, "lower.y.Icc_plus": icc_plus, "lower.y.Icc_minus": icc_minus, "spin.speed": w},
                         {"lower": None})
    assert win.exact and win.revolutions == N_REV and (win.start, win.end) == (0, len(t))
    assert out["speed_rpm"] == pytest.approx(3000.0, rel=1e-12)
    expect = {"Ys_mean_um": 3.0, "Ys_1x_amp_um": 5.0, "Ys_1x_phase_deg": 30.0, "Ys_2x_amp_um": 0.8, "Ys_2x_phase_deg": -60.0,
              "Ys_3x_amp_um": 0.3, "Ys_3x_phase_deg": 120.0, "Ys_sub_amp_um": 1.5, "Ys_sub_order": sub_order,
              "I_mean_A": 0.0, "I_1x_amp_A": 0.02, "I_1x_phase_deg": 55.0, "I_2x_amp_A": 0.004, "I_3x_amp_A": 0.0,
              "I_Ys_1x_phase_deg": 25.0, "I_Ys_1x_gain": 0.02 / 5e-6}
    for k, v in expect.items():
        assert out[f"lower.y.{k}"] == pytest.approx(v, abs=1e-9 * max(1.0, abs(v))), k


def test_phase_without_keyphasor_refers_to_the_recording_start_relative_phase_does_not():
    t, w = timebase()
    t_key = t[0] - 0.0031  # the keyphasor mark before the recording starts
    y, i_star = line(t, 5e-6, 1, 30, t_key), line(t, 0.02, 1, 70, t_key)
    chans = {"upper.z.Ys": y, "upper.z.Icc_plus": 1 - i_star, "upper.z.Icc_minus": 1 + i_star}
    with_key, _ = F.extract(t, {**chans, "spin.angle": 2 * math.pi * F_ROT * (t - t_key)}, {"upper": None})
    without, _ = F.extract(t, {**chans, "spin.speed": w}, {"upper": None})
    assert with_key["upper.z.Ys_1x_phase_deg"] == pytest.approx(30.0, abs=1e-9)
    shift = math.degrees(2 * math.pi * F_ROT * (t[0] - t_key))
    assert without["upper.z.Ys_1x_phase_deg"] == pytest.approx((30.0 + shift + 180) % 360 - 180, abs=1e-9)
    for d in (with_key, without):
        assert d["upper.z.I_Ys_1x_phase_deg"] == pytest.approx(40.0, abs=1e-9)


@pytest.mark.parametrize("sense, direction", [(1.0, 1.0), (-1.0, -1.0)])
def test_orbit_ellipticity_and_direction(sense, direction):
    t, w = timebase()
    phi = 2 * math.pi * F_ROT * (t - t[0])
    a, b = 8e-6, 3e-6
    y, z = a * np.cos(phi + 0.4), sense * b * np.sin(phi + 0.4)
    out, _ = F.extract(t, {"lower.y.Ys": y, "lower.z.Ys": z, "spin.speed": w}, {"lower": None})
    assert out["lower.orbit_major_um"] == pytest.approx(8.0, rel=1e-9)
    assert out["lower.orbit_minor_um"] == pytest.approx(3.0, rel=1e-9)
    assert out["lower.orbit_ellipticity"] == pytest.approx(b / a, rel=1e-9)
    assert out["lower.orbit_direction"] == direction


def test_touchdowns_from_a_counter_and_from_a_contact_flag():
    t, w = timebase()
    contact = np.zeros(len(t))
    for start in (100, 900, 901, 2500, 3990):  # 901 continues the contact begun at 900
        contact[start:start + 40 if start != 900 else start + 1] = 1.0
    edges = 4
    counter = 7.0 + np.cumsum(np.concatenate(([0.0], (contact[1:] > 0.5) & (contact[:-1] < 0.5))))
    assert F.count_touchdowns(contact=contact) == edges
    assert F.count_touchdowns(counter=counter) == edges
    chans = {"lower.y.Ys": line(t, 1e-6, 1, 0, t[0]), "spin.speed": w}
    a, _ = F.extract(t, {**chans, "lower_retainer.touchdowns": counter}, {"lower": "lower_retainer"})
    b, _ = F.extract(t, {**chans, "lower_retainer.contact": contact}, {"lower": "lower_retainer"})
    assert a["lower.touchdown_count"] == b["lower.touchdown_count"] == edges
    # The contact share: the flag's samples in contact over the window's (the window is the whole
    # recording here: 20 revolutions of 200 samples), only where the flag is recorded.
    assert len(t) == 4000 and b["lower.contact_share"] == pytest.approx(float(np.sum(contact)) / len(t), abs=1e-15)
    assert "lower.contact_share" not in a


def test_line_noise_of_white_noise():
    t, w = timebase(n_rev=200)
    s = 0.5e-6
    noise = np.random.default_rng(7).normal(0.0, s, len(t))
    est = F.line_noise(noise, H, F_ROT)
    # Each line's |2X/N|^2 is exponential with mean 4 s^2 / N; the median of n ~ 16,000 lines has
    # a relative standard error of 1 / (ln 2 sqrt(n)) ~ 1.1%, its square root half that: 5% is
    # about ten standard errors.
    assert est == pytest.approx(2 * s / math.sqrt(len(t)), rel=0.05)


def test_band_noise_of_white_noise_beside_lines():
    # The noise around 2x and in the sub-synchronous band: white noise of RMS s gives 2 s / sqrt(N)
    # per line there too, and strong 1x-3x lines on their exact bins do not enter it. About 180
    # lines within half an order of 2x over 200 revolutions, less the harmonics' own: the median's
    # relative error of the amplitude is about 1 / (2 ln 2 sqrt(180)) ~ 5%; 20% is four of them.
    t, w = timebase(n_rev=200)
    s = 0.5e-6
    phi = 2 * math.pi * F_ROT * (t - t[0])
    x = np.random.default_rng(11).normal(0.0, s, len(t)) + 50e-6 * np.cos(phi) + 20e-6 * np.cos(2 * phi) + 5e-6 * np.cos(3 * phi)
    expected = 2 * s / math.sqrt(len(t))
    assert F.band_noise(x, H, F_ROT, 1.5, 2.5) == pytest.approx(expected, rel=0.2)
    assert F.band_noise(x, H, F_ROT, 0.0, F.SUBSYNC_BELOW) == pytest.approx(expected, rel=0.2)
    assert math.isnan(F.band_noise(x[:400], H, F_ROT, 1.9, 2.1))  # two revolutions: no line there but 2x's


def test_window_is_the_last_whole_revolutions():
    t, w = timebase()
    t2, w2 = t[:-37], w[:-37]  # 19.815 revolutions
    out, win = F.extract(t2, {"lower.y.Ys": line(t2, 2e-6, 1, 15, t2[0]), "spin.speed": w2}, {"lower": None})
    assert win.revolutions == 19 and win.exact and win.end == len(t2) and win.end - win.start == 19 * 200
    assert out["lower.y.Ys_1x_amp_um"] == pytest.approx(2.0, rel=1e-9)


def good_recording():
    t, w = timebase()
    y = line(t, 5e-6, 1, 0, t[0])
    return Recording(t, {"lower.y.Ys": y, "lower.y.Icc_plus": 1 - 0.01 * y / 5e-6, "lower.y.Icc_minus": 1 + 0.01 * y / 5e-6,
                         "spin.speed": w}, "rec.csv")


def test_a_good_recording_passes_and_round_trips_through_csv_and_parquet(tmp_path):
    rec = good_recording()
    assert validate(rec, LAYOUT) == pytest.approx(2 * math.pi * F_ROT)
    for suffix in (".csv", ".parquet"):
        path = write_recording(tmp_path / f"r{suffix}", rec.time, rec.channels)
        back = read_recording(path)
        assert np.array_equal(back.time, rec.time)
        assert all(np.array_equal(back.channels[k], v) for k, v in rec.channels.items())


def bad(rec: Recording, **changes) -> Recording:
    chans = dict(rec.channels)
    for k, v in changes.items():
        if v is None:
            chans.pop(k.replace("__", "."))
        else:
            chans[k.replace("__", ".")] = v
    return Recording(rec.time, chans, rec.source)


@pytest.mark.parametrize("make, names", [
    (lambda r: bad(r, lower__y__Ys=np.where(np.arange(len(r.time)) == 17, np.nan, r.channels["lower.y.Ys"])),
     ["`lower.y.Ys`", "not finite", "row 18"]),
    (lambda r: bad(r, AMB1__y__Ys=r.channels["lower.y.Ys"]), ["`AMB1.y.Ys`", "not a channel of machine 'demo'"]),
    (lambda r: bad(r, spin__speed=None), ["`spin.speed`"]),
    (lambda r: bad(r, lower__y__Icc_minus=None), ["`lower.y.Icc_minus` is missing"]),
    (lambda r: bad(r, spin__speed=r.channels["spin.speed"] * np.linspace(1.0, 1.1, len(r.time))), ["`spin.speed`", "steady"]),
    (lambda r: Recording(r.time[::35], {k: v[::35] for k, v in r.channels.items()}, r.source),
     ["`time`", "too low for the 3x line", "300 Hz"]),
    (lambda r: Recording(r.time[:700], {k: v[:700] for k, v in r.channels.items()}, r.source),
     ["`time`", "3.5 revolutions", "at least 4"]),
])
def test_bad_recordings_are_refused_naming_the_column(make, names):
    with pytest.raises(RecordingError) as e:
        validate(make(good_recording()), LAYOUT)
    for n in names:
        assert n in str(e.value)


def test_a_recording_without_time_is_refused(tmp_path):
    rec = good_recording()
    import pandas as pd

    pd.DataFrame({"t": rec.time, **rec.channels}).to_csv(tmp_path / "r.csv", index=False)
    with pytest.raises(RecordingError, match="no `time` column"):
        read_recording(tmp_path / "r.csv")


def test_mean_slope_of_a_ramp_beside_harmonics():
    t, w = timebase()
    x = 2e-6 + 7e-6 * (t - t[0]) + line(t, 5e-6, 1, 30, t[0]) + line(t, 1e-6, 2, -45, t[0])
    half = (N_REV // 2) * 200
    assert F.mean_slope(x, H, half) == pytest.approx(7e-6, rel=1e-9)
    out, _ = F.extract(t, {"lower.y.Ys": x, "spin.speed": w}, {"lower": None})
    assert out["lower.y.Ys_slope_um_s"] == pytest.approx(7.0, rel=1e-9)


def test_mean_slope_of_white_noise_scatters_by_twice_the_line_noise_over_the_window():
    # The diagnosis's noise of a slope (`Classifier.noise_sigma`): 2 eps / T, eps the noise per
    # line (here of the sub-synchronous band, as there), T the window. 400 windows of 10
    # revolutions: the standard deviation's relative standard error is 1 / sqrt(800), 3.5%; 12%.
    t, _ = timebase(n_rev=10)
    n, s = len(t), 0.5e-6
    rng = np.random.default_rng(21)
    half = n // 2
    slopes, eps = [], []
    for _ in range(400):
        x = rng.normal(0.0, s, n)
        slopes.append(F.mean_slope(x, H, half))
        eps.append(F.band_noise(x, H, F_ROT, 0.0, F.SUBSYNC_BELOW))
    assert float(np.std(slopes)) == pytest.approx(2 * float(np.mean(eps)) / (n * H), rel=0.12)


def pid(samples, a_pr, b_dif, c_int, t2):
    """The paper's PID (fmu-amb/src/controller/pid.rs) on the samples S: I*_k from S_k-1 and
    S_k-2 (S_-1 = S_0: no derivative kick), the sum of S_0..S_k-1."""
    s1 = np.concatenate(([0.0], samples[:-1]))
    s2 = np.concatenate(([0.0, samples[0]], samples[:-2]))
    return a_pr * s1 + b_dif * (s1 - s2) / t2 + c_int * t2 * np.cumsum(s1)


def pid_b(a_pr, b_dif, c_int, t2):
    """The input's coefficients in I*_k - I*_k-1 = b1 S_k-1 + b2 S_k-2 + b3 S_k-3."""
    return np.array([a_pr + b_dif / t2 + c_int * t2, -(a_pr + 2 * b_dif / t2), b_dif / t2])


def parity_expected(b, sigma_d):
    """The residual of a white input error of RMS sigma_d per RMS step: |b| sigma_d."""
    return float(np.linalg.norm(b)) * sigma_d


GAINS = [(4000.0, 6.0, 2e5), (2.5e4, 40.0, 0.0), (800.0, 1.5, 5e4)]


@pytest.mark.parametrize("gains", GAINS)
def test_parity_residual_of_the_pid_is_rounding_whatever_its_gains(gains):
    rng = np.random.default_rng(3)
    y = rng.normal(0.0, 1e-6, 20000)
    i = 0.1 + pid(y, *gains, H)
    scale = float(np.linalg.norm(pid_b(*gains, H)))
    assert F.parity_residual(y, i) < 1e-9 * scale
    # A controller at T2 = 2 h: it samples every second recorded step, half a period late, on the
    # line through the last two inputs, and holds its output for two steps.
    k = np.arange(1, len(y), 2)
    samples = y[k] + 0.5 * (y[k] - y[k - 1])
    held = np.repeat(pid(samples, *gains, 2 * H), 2)[:len(y) - 1]
    assert F.hold_period(held) == 2
    assert F.parity_residual(y[1:], held) < 1e-9 * scale


def test_parity_residual_leaves_out_the_clamped_commands():
    # The commands I0 -+ I* clamped to [0, Imax] for a fifth of the samples: there the recorded
    # I* is not the law's; over the rest the law fits to rounding.
    gains = GAINS[0]
    rng = np.random.default_rng(4)
    y = rng.normal(0.0, 1e-6, 20000)
    i = pid(y, *gains, H)
    i0 = float(np.quantile(np.abs(i), 0.8))
    plus, minus = np.clip(i0 - i, 0.0, 2 * i0), np.clip(i0 + i, 0.0, 2 * i0)
    valid = F.unclamped(plus, minus)
    assert 0.15 < 1 - valid.mean() < 0.25
    recorded = F.control_current(plus, minus)
    scale = float(np.linalg.norm(pid_b(*gains, H)))
    assert F.parity_residual(y, recorded) > 1e-3 * scale
    assert F.parity_residual(y, recorded, valid) < 1e-9 * scale


@pytest.mark.parametrize("gains", GAINS)
def test_parity_residual_of_jitter_and_lost_samples(gains):
    rng = np.random.default_rng(5)
    n = 40000
    y = rng.normal(0.0, 1e-6, n)
    dy = np.diff(y, prepend=y[0])
    b = pid_b(*gains, H)
    # Jitter: the sample at t_k + delta_k on the line through the last two inputs. Sampled
    # errors e = d dY with d ~ N(0, sigma_d): the residual's RMS over N = 40,000 scatters by
    # about sqrt(8 / N) / 2 = 0.7% (e's kurtosis is 9); 3% is four of that.
    for sigma_d in (0.01, 0.05, 0.2):
        d = sigma_d * rng.standard_normal(n)
        j = F.parity_residual(y, pid(y + d * dy, *gains, H))
        assert j == pytest.approx(parity_expected(b, sigma_d), rel=0.03)
    # Lost samples with probability p, each reading the previous sample again: e_k = -dY_k with
    # probability p, an error of RMS sqrt(p) per RMS step, except after a lost sample (p^2 of
    # them, repeating further back, and e no longer white): 10% covers p = 0.05.
    p = 0.05
    lost = rng.uniform(size=n) < p
    s = y.copy()
    for k in np.flatnonzero(lost):
        if k:
            s[k] = s[k - 1]
    j = F.parity_residual(y, pid(s, *gains, H))
    assert j == pytest.approx(parity_expected(b, math.sqrt(p)), rel=0.1)


def test_parity_residual_of_the_controller_fmu_under_jitter(tmp_path):
    """The test stand's controller FMU alone, white sensor signals at every T2, a jitter of 5 us
    RMS on lower.y from t = 0: its commands' residual per RMS step is |b| sigma_d with b its
    PID's coefficients and sigma_d = 5 us / T2 (N = 20,000: 1% scatter; 3%); lower.z, without
    jitter, rounding."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    from conftest import EXAMPLES, exported
    from machine_file import MachineFile

    mf = MachineFile(EXAMPLES["test-stand"])
    path = exported("test-stand").amb
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path), unzipdir=str(tmp_path)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="amb")
    jitter, n = 5e-6, 20000
    axes = [c.name for c in mf.radial]
    rng = np.random.default_rng(9)
    y = rng.normal(0.0, 1e-6, (n, len(axes)))
    out = np.zeros((n, len(axes), 2))
    slave.instantiate()
    try:
        slave.setReal([vr["lower.y.fault.jitter"], vr["lower.y.fault.t_jitter"]], [jitter, 0.0])
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        ins = [vr[f"{a}.Ys"] for a in axes]
        outs = [vr[f"{a}.{c}"] for a in axes for c in ("Icc_plus", "Icc_minus")]
        for k in range(n):
            slave.setReal(ins, list(y[k]))
            slave.doStep(currentCommunicationPoint=k * mf.T2, communicationStepSize=mf.T2)
            out[k] = np.reshape(slave.getReal(outs), (len(axes), 2))
    finally:
        slave.terminate()
        slave.freeInstance()
    ch = {c.name: c for c in mf.radial}
    for a, jittered in (("lower.y", True), ("lower.z", False)):
        k = axes.index(a)
        i = F.control_current(out[:, k, 0], out[:, k, 1])
        c = ch[a]
        b = pid_b(c.A_pr, c.B_dif, c.C_int, mf.T2)
        j = F.parity_residual(y[:, k], i)
        if jittered:
            assert j == pytest.approx(parity_expected(b, jitter / mf.T2), rel=0.03)
        else:
            assert j < 1e-9 * float(np.linalg.norm(b))


def test_line_amplitudes_separate_close_lines_over_a_window_of_no_whole_periods():
    """Five lines, two of them 2.5 resolutions apart, a constant and a trend over 0.6789 s: the
    least squares give back every complex amplitude to rounding; a line within one resolution of
    an earlier one, and one above the Nyquist frequency, come back nan."""
    t = 0.123 + H * np.arange(6789)
    freqs = [50.0, 75.0, 25.0, 175.0, 78.7]
    X = np.array([2e-6 * np.exp(0.3j), 1e-5 * np.exp(-2.0j), 4e-8 * np.exp(1.1j), 3e-7j, 5e-7])
    x = 3e-6 + 2e-6 * (t - t.mean()) + sum(np.real(a * np.exp(2j * math.pi * f * t)) for a, f in zip(X, freqs))
    fit = F.line_amplitudes(x, t, [2 * math.pi * f * t for f in freqs], freqs)
    assert np.max(np.abs(fit - X)) < 1e-12 * np.max(np.abs(X))
    near = F.line_amplitudes(x, t, [2 * math.pi * f * t for f in (75.0, 75.5, 6000.0)], (75.0, 75.5, 6000.0))
    assert np.isfinite(near[0]) and np.isnan(near[1]) and np.isnan(near[2])


def test_probes_are_read_from_the_start_values_and_a_missing_frequency_is_named():
    values = {"upper.z.probe.amplitude": 0.2, "upper.z.probe.frequency": 30.0, "lower.y.probe.amplitude": 0.1,
              "lower.y.probe.frequency": 75.0, "lower.z.probe.amplitude": 0.0, "crack.x": 0.2}
    assert F.probes_of(values) == (F.Probe("lower.y", 0.1, 75.0), F.Probe("upper.z", 0.2, 30.0))
    with pytest.raises(ValueError, match="upper.y.probe.frequency"):
        F.probes_of({"upper.y.probe.amplitude": 0.1})


def test_probe_line_and_sidebands_come_back_and_leave_the_mean_and_the_subsynchronous_line_alone():
    """Y_s: 1x, a DC offset, a sub-synchronous line on a bin at 0.25x, the probe's response at
    21.3 Hz (off every bin, 20 times the sub-synchronous line) and its sidebands at 2x -+ 21.3 Hz:
    the probe line and its two 2x sidebands come back, its 1x sidebands are 0, and the mean, the 1x and the sub-synchronous line are those without the
    probe (its fitted lines are taken out before the DFT). The sub-synchronous line, which the fit
    does not model, leaks into the probe's through the Hann taper's sidelobes at 3.5 resolutions,
    below 1% of its 0.5 um: 1e-3 relative on the probe line, 5e-3 um on the others."""
    t, speed = timebase()
    phi = F.spin_angle(t, speed)
    fp, ap, s_lo, s_hi = 21.3, 10e-6, 0.3e-6, 0.4e-6
    y = (1e-6 + 5e-6 * np.cos(phi + 0.2) + 0.5e-6 * np.cos(0.25 * phi)
         + ap * np.sin(2 * math.pi * fp * t) + s_lo * np.cos(2 * math.pi * (2 * F_ROT - fp) * t)
         + s_hi * np.cos(2 * math.pi * (2 * F_ROT + fp) * t))
    channels = {"spin.speed": speed, "lower.y.Ys": y}
    out, _ = F.extract(t, channels, {"lower": None}, (F.Probe("lower.y", 0.1, fp),))
    assert out["lower.y.Ys_probe1_amp_um"] == pytest.approx(10.0, rel=1e-3)
    assert out["lower.y.Ys_probe1_sb2m_amp_um"] == pytest.approx(0.3, abs=5e-3)
    assert out["lower.y.Ys_probe1_sb2p_amp_um"] == pytest.approx(0.4, abs=5e-3)
    assert max(out["lower.y.Ys_probe1_sb1m_amp_um"], out["lower.y.Ys_probe1_sb1p_amp_um"]) < 5e-3
    assert out["lower.y.Ys_1x_amp_um"] == pytest.approx(5.0, abs=5e-3)
    assert out["lower.y.Ys_mean_um"] == pytest.approx(1.0, abs=5e-3)
    assert out["lower.y.Ys_sub_amp_um"] == pytest.approx(0.5, abs=5e-3)
    assert out["lower.y.Ys_sub_order"] == pytest.approx(0.25, abs=1e-9)



def test_coil_current_means_with_the_probe_line_taken_out():
    # The amplifiers' coil currents: I0 -+ I* with a 0.2 A probe line at 21.3 Hz (off every bin, so
    # that its mean over the window is not 0) and a 1x line; a lost + coil carries none.
    t, speed = timebase()
    phi = F.spin_angle(t, speed)
    i_star = 0.2 * np.sin(2 * math.pi * 21.3 * t) + 0.05 * np.cos(phi)
    channels = {"spin.speed": speed, "lower.y.Ys": 1e-6 * np.cos(phi), "lower.y.plus.current": 0.9 - i_star,
                "lower.y.minus.current": 0.9 + i_star, "lower.z.plus.current": np.zeros_like(t)}
    out, _ = F.extract(t, channels, {"lower": None}, (F.Probe("lower.y", 0.2, 21.3),))
    assert abs(float(np.mean(0.2 * np.sin(2 * math.pi * 21.3 * t)))) > 1e-3  # what the fit takes out
    assert out["lower.y.Icoil_plus_mean_A"] == pytest.approx(0.9, abs=1e-9)
    assert out["lower.y.Icoil_minus_mean_A"] == pytest.approx(0.9, abs=1e-9)
    assert out["lower.z.Icoil_plus_mean_A"] == 0.0 and "lower.z.Icoil_minus_mean_A" not in out


@pytest.mark.parametrize("gains", GAINS[:2])
def test_parity_residual_with_a_probe_on_the_channel_is_rounding(gains):
    """The PID's command with the probe's sine added (one sample late, as the FMU adds it): with
    the sine's columns in the model the residual is rounding; without them it is not."""
    rng = np.random.default_rng(4)
    y = rng.normal(0.0, 1e-6, 20000)
    t = H * np.arange(len(y))
    probe = 0.05 * np.sin(2 * math.pi * 75.0 * (t - H))
    i = 0.1 + pid(y, *gains, H) + probe
    scale = float(np.linalg.norm(pid_b(*gains, H)))
    assert F.parity_residual(y, i, None, t, [75.0]) < 1e-9 * scale
    assert F.parity_residual(y, i) > 1e-3 * scale


def test_the_hann_tapered_fit_scatters_by_the_taper_noise_power_over_white_noise():
    # TAPER_NOISE_POWER against the weights themselves, N sum w^2 / (sum w)^2 (3/2 for the Hann
    # window), and against the scatter of a fitted line over white noise of RMS s: each of its
    # cosine and sine coefficients has the variance 2 s^2 / N x TAPER_NOISE_POWER (the
    # rectangular window's 2 s^2 / N times the taper's). 400 draws, two coefficients each: the
    # variance estimate scatters by sqrt(2 / 800) = 5%, allowed 15%.
    n = 4000
    w = 0.5 * (1.0 - np.cos(2 * math.pi * (np.arange(n) + 0.5) / n))
    assert n * np.sum(w ** 2) / np.sum(w) ** 2 == pytest.approx(F.TAPER_NOISE_POWER, rel=1e-9)
    t = H * np.arange(n)
    rng = np.random.default_rng(11)
    fits = np.array([F.line_amplitudes(rng.normal(0.0, 1.0, n), t, [2 * math.pi * 137.3 * t], [137.3])[0] for _ in range(400)])
    variance = np.mean(np.concatenate([fits.real, fits.imag]) ** 2)
    assert variance == pytest.approx(2.0 / n * F.TAPER_NOISE_POWER, rel=0.15)
