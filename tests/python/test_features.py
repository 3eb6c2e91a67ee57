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
