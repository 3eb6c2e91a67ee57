"""The signatures an AMB machine can measure, per axis and per bearing: the one feature code of the
campaigns (their table's `<b>.<ax>.<feature>` columns) and of `scripts/diagnose`.

An AMB is its own sensor: besides the sensor signal Y_s (`<b>.<ax>.Ys`, m) it knows its control
current I* (A), the bearing force's command. From the coil current commands of the + and - magnets
(`Icc_plus` = I0 - I*, `Icc_minus` = I0 + I*, unclamped) I* = (Icc_minus - Icc_plus) / 2.

Per axis, of Y_s and of I* over the analysis window:
- `<s>_mean`: the mean (DC offset);
- `<s>_<k>x_amp`, `<s>_<k>x_phase_deg` for k = 1, 2, 3: the amplitude and phase of X_k in
  x(t) = Re(X_k e^{i k phi(t)}), X_k = 2 mean(x e^{-i k phi}) (phi the spin angle);
- `<s>_sub_amp`, `<s>_sub_order`: the strongest component between 0 and 0.9x (DC excluded) of the
  rectangular-window DFT, its amplitude and its frequency in orders of the rotation frequency;
- `<s>_noise`: the noise per DFT line, sqrt(mean |2 X_j / N|^2) over the lines above 3.5x that are
  not multiples of the rotation frequency (the median of |2 X_j / N|^2 over ln 2: white noise of
  variance s^2 gives 2 s / sqrt(N));
- `<s>_<k>x_noise`, `<s>_sub_noise`: the same over the lines within half an order of kx, and over
  the sub-synchronous band (`band_noise`): the noise as the closed loop shapes it where the lines
  are measured;
- `<s>_slope`: the mean's rate of change, (mean of the last n/2 revolutions - mean of the first
  n/2) over the time between their centres (`mean_slope`): a drifting signal, which a constant
  offset is not;
- `I_Ys_1x_phase_deg`, `I_Ys_1x_gain`: phase and magnitude of I*_1 / Y_s,1 (A/m), the bearing's
  dynamic response at 1x, which no choice of the time origin changes;
- `I_Ys_residual`: the controller's parity residual (`parity_residual`), the part of I* that no
  linear time-invariant law of the recorded Y_s explains, per RMS step of Y_s and relative to
  |I*_1 / Y_s,1| (nan without a 1x line): 0 up to rounding for a healthy digital controller, the
  sampling faults' signature (a jittered or lost sample is an input error the law passes on).
With the controller's sine generators on (`Probe`, the FMU's `<b>.<ax>.probe.amplitude` and
`.frequency`: active diagnosis, as an AMB can excite its own rotor), per probe n (1, 2, ... in
`probes_of` order) and axis, of Y_s and of I*:
- `<s>_probe<n>_amp_<unit>`: the line at the probe's frequency f_p, the rotor's response to it
  (of I* on the probed axis: the ISO 14839-3 sensitivity times the probe's amplitude);
- `<s>_probe<n>_sb<k>m_amp_<unit>`, `<s>_probe<n>_sb<k>p_amp_<unit>`, k = 1, 2: |X(|k f_rot - f_p|)|
  and |X(k f_rot + f_p)|, the sidebands that a stiffness varying with the rotation angle makes of
  the probe's response (a rotor whose bending stiffness differs between two directions, an open
  or breathing crack, modulates at 2x; a symmetric rotor has none);
- `<s>_probe<n>_noise_<unit>`, `<s>_probe<n>_sb<k>m_noise_<unit>`, `..._sb<k>p_noise_<unit>`: the
  noise per line around each.
All lines (1x, 2x, 3x, the probes' and their sidebands) are fitted together by least squares with
a Hann taper, a constant and a trend (`LineFit`, built once per window), so none leaks into
another; the fitted probe lines are taken out of the signal before its mean, slope,
sub-synchronous line and noise are measured (and their bins left out of the last two), and the
probes' sines (known: the generator's phase is locked to the time) are columns of the parity
model.

Per axis, when the amplifiers' coil currents are recorded (`<b>.<ax>.plus.current`,
`.minus.current`): `Icoil_plus_mean_A`, `Icoil_minus_mean_A`, each coil's mean current (of what the
probes' fitted lines leave), which the commands do not tell when an amplifier cannot follow them:
a lost coil carries none, a supply too low for the bias or a current limit below it holds less.

Per bearing: the 1x orbit of (Y_s,y, Y_s,z): forward and backward circle radii
R_f = |Y + iZ| / 2, R_b = |Y - iZ| / 2 (y -> z the spin sense), semi-axes R_f + R_b and |R_f - R_b|,
`orbit_ellipticity` minor / major, `orbit_direction` +1 forward, -1 backward; `touchdown_count`: the
contacts of the retainer nearest to the bearing during the window (the increase of its
`<r>.touchdowns` counter, or the rising edges of `<r>.contact`); `contact_share`: the share of the
window the rotor touches that retainer (the mean of `<r>.contact`, when it is recorded), which,
unlike the count, a rotor resting on the retainer keeps when sensor noise makes it chatter.

Units in the names: `_um` displacements in micrometres, `_A` currents in amperes, `_um_s` and `_A_s`
their rates per second.

The window: the largest whole number of revolutions at the end of the recording
(`whole_revolutions`); when the revolutions are a whole number of samples, the 1x, 2x and 3x lines
fall exactly on DFT bins of the rectangular window (no leakage). phi is `spin.angle` when it is
recorded, else the integral of `spin.speed` from the first sample (trapezoidal rule): without a
keyphasor the phases refer to the recording's start, which is why the diagnosis uses only the
relative phase `I_Ys_1x_phase_deg`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

HARMONICS = (1, 2, 3)
SUBSYNC_BELOW = 0.9
"""The sub-synchronous band is 0 < f < SUBSYNC_BELOW * f_rot."""
MIN_REVOLUTIONS = 4
"""The shortest analysis window: the sub-synchronous band then holds at least 3 DFT bins
(resolution f_rot / 4)."""
SIGNALS = {"Ys": ("um", 1e6), "I": ("A", 1.0)}
"""Feature prefix -> (unit suffix, factor from SI)."""


@dataclass(frozen=True)
class Probe:
    """The controller's sine generator on one channel: `amplitude` sin(2 pi `frequency` t) (A, Hz)
    added to the channel's I* (the controller FMU's `<axis>.probe.amplitude`, `.frequency`)."""

    axis: str
    amplitude: float
    frequency: float


def probes_of(parameters: Mapping[str, float]) -> tuple[Probe, ...]:
    """The probes that start values switch on: every `<b>.<ax>.probe.amplitude` > 0, with its
    `.probe.frequency` (which must be given and positive), sorted by axis."""
    out = []
    for key, amplitude in parameters.items():
        if not key.endswith(".probe.amplitude") or float(amplitude) == 0.0:
            continue
        axis = key[:-len(".probe.amplitude")]
        frequency = parameters.get(f"{axis}.probe.frequency")
        if frequency is None or not float(frequency) > 0.0:
            raise ValueError(f"{axis}.probe.amplitude = {amplitude} A needs {axis}.probe.frequency > 0 Hz (got {frequency})")
        out.append(Probe(axis, float(amplitude), float(frequency)))
    return tuple(sorted(out, key=lambda p: p.axis))


TAPER_NOISE_POWER = 1.5
"""The variance of a line fitted with the Hann taper (`LineFit`) over white noise, relative
to the rectangular window's: N sum w^2 / (sum w)^2 = 3/2."""
SIDEBANDS = (1, 2)
"""The orders k of the probes' sidebands k f_rot +- f_p."""
LINE_SPACING_RATE = max(HARMONICS) + max(SIDEBANDS)
"""The fastest that the spacing of two fitted lines (`probe_line_clash`) changes with f_rot: a
harmonic k f_rot against a sideband |k' f_rot -+ f_p| moves by k + k' per Hz of f_rot."""


def probe_lines(probes, f_rot: float) -> list[tuple[str, float]]:
    """(feature stem, frequency in Hz) of every probe line and sideband: `probe<n>` at f_p,
    `probe<n>_sb<k>m` at |k f_rot - f_p| and `probe<n>_sb<k>p` at k f_rot + f_p. The two sidebands
    of a pair are features of their own: the lower one may lie deep in the sub-synchronous band,
    where the loop shapes the sensor noise tenfold, the upper one where the noise is white."""
    out = []
    for n, p in enumerate(probes, start=1):
        out.append((f"probe{n}", p.frequency))
        for k in SIDEBANDS:
            out += [(f"probe{n}_sb{k}m", abs(k * f_rot - p.frequency)), (f"probe{n}_sb{k}p", k * f_rot + p.frequency)]
    return out


def probe_line_clash(probes, f_rot: float, span: float) -> str | None:
    """Why the lines of `probes` cannot all be told apart over a window of `span` s at the
    rotation frequency f_rot (Hz): two of the fitted lines (the 1x-3x harmonics, the probes' lines
    and sidebands, `probe_lines`) closer than two resolutions 2 / span, or one at 0 Hz; None when
    they can. (`LineFit` gives nan for a line within one resolution of another, and a
    database feature that is nan at one speed leaves the diagnosis.)"""
    named = [(f"{k}x", k * f_rot) for k in HARMONICS] + list(probe_lines(probes, f_rot))
    for i, (a, fa) in enumerate(named):
        if fa * span < 2.0:
            return f"{a} at {fa:.3g} Hz is within two resolutions of 0 Hz"
        for b, fb in named[:i]:
            if abs(fa - fb) * span < 2.0:
                return f"{a} at {fa:.4g} Hz and {b} at {fb:.4g} Hz are within two resolutions ({2.0 / span:.3g} Hz)"
    return None


class LineFit:
    """The least-squares fit of lines of known phase in a window, its pseudo-inverse computed once
    and applied to every channel of the recording (they share the time base and the lines).

    The model is x(t) = c0 + c1 (t - mean t) + sum_j Re(X_j e^{i theta_j(t)}) + e, weighted with a
    Hann taper over the window; theta_j is the phase of line j (rad, an array over t: k phi for the
    k-th harmonic, 2 pi f_p t for a probe) and f_j its frequency (Hz). The lines are estimated
    together, so that none leaks into another however the window ends; the taper keeps what the
    model leaves out (a sub-synchronous whirl, the lines of other orders) from leaking into them
    beyond its sidelobes (below 1% three resolutions away, falling as the cube of the distance).
    It costs white noise a factor sqrt(`TAPER_NOISE_POWER`) in a line's scatter. A line whose
    frequency is within one resolution 1 / T of an earlier one's, at or below 0, or at or above the
    Nyquist frequency, gets nan (it cannot be told apart)."""

    def __init__(self, t: np.ndarray, phases, freqs):
        t = np.asarray(t, float)
        span = float(t[-1] - t[0]) if len(t) > 1 else 0.0
        nyquist = 0.5 / float(np.mean(np.diff(t))) if len(t) > 1 else 0.0
        freqs = [float(f) for f in freqs]
        self.keep: list[int] = []
        for j, f in enumerate(freqs):
            if f <= 0.0 or f >= nyquist or any(abs(f - freqs[i]) * span < 1.0 for i in self.keep):
                continue
            self.keep.append(j)
        self.n_lines = len(freqs)
        self.root_w = np.sqrt(0.5 * (1.0 - np.cos(2 * math.pi * (np.arange(len(t)) + 0.5) / len(t))))
        self.design = None
        """N x (2 + 2 n_kept): the constant, the trend, and cos theta_j, sin theta_j per kept line."""
        self.solve = None
        """(2 + 2 n_kept) x N: the weighted design's pseudo-inverse times the taper's root, so that
        the coefficients are `solve @ x`."""
        if self.keep:
            tc = t - float(np.mean(t))
            cols = [np.ones_like(t), tc]
            for j in self.keep:
                w = np.asarray(phases[j], float)
                cols += [np.cos(w), np.sin(w)]
            self.design = np.column_stack(cols)
            self.solve = np.linalg.pinv(self.design * self.root_w[:, None]) * self.root_w

    def amplitudes(self, x: np.ndarray) -> np.ndarray:
        """The complex amplitudes X_j of the lines in x (length N), nan for the lines not kept."""
        out = np.full(self.n_lines, complex(math.nan, math.nan))
        if self.solve is not None:
            coef = self.solve @ np.asarray(x, float)
            out[self.keep] = coef[2::2] - 1j * coef[3::2]
        return out

    def without_lines(self, x: np.ndarray, first: int) -> np.ndarray:
        """x less its fitted lines j >= `first` (those kept), Re(X_j e^{i theta_j})."""
        x = np.array(x, float)
        if self.solve is None:
            return x
        cols = [2 + 2 * n + c for n, j in enumerate(self.keep) if j >= first for c in (0, 1)]
        if cols:
            x -= self.design[:, cols] @ (self.solve[cols] @ x)
        return x


def line_amplitudes(x: np.ndarray, t: np.ndarray, phases, freqs) -> np.ndarray:
    """The complex amplitudes of the lines in one signal x(t) (`LineFit`)."""
    return LineFit(t, phases, freqs).amplitudes(x)


def _away_from(f: np.ndarray, df: float, exclude) -> np.ndarray:
    """The DFT bins (frequencies `f`, spacing `df`) more than 1.5 lines away from every frequency of
    `exclude` (Hz)."""
    ok = np.ones(len(f), bool)
    for g in exclude:
        ok &= np.abs(f - g) > 1.5 * df
    return ok


@dataclass(frozen=True)
class Window:
    """Samples [start, end) of the recording: `revolutions` whole revolutions at mean speed
    `omega` (rad/s); `exact` when they are a whole number of samples."""

    start: int
    end: int
    revolutions: int
    omega: float
    exact: bool


def unclamped(icc_plus: np.ndarray, icc_minus: np.ndarray) -> np.ndarray:
    """The samples where neither command I0 -+ I* is clamped to [0, Imax]: neither is 0, and their
    sum is 2 I0 (up to rounding), the sum's most common value. A command at Imax below 2 I0
    changes the sum; at or above 2 I0 the other command is at 0 by then."""
    plus, minus = np.asarray(icc_plus, float), np.asarray(icc_minus, float)
    total = plus + minus
    values, counts = np.unique(np.round(total, 9), return_counts=True)
    mode = values[np.argmax(counts)]
    return (plus != 0.0) & (minus != 0.0) & (np.abs(total - mode) <= 1e-9 * max(1.0, abs(mode)))


def control_current(icc_plus: np.ndarray, icc_minus: np.ndarray) -> np.ndarray:
    """I* = (Icc_minus - Icc_plus) / 2 from the two coil current commands (exact while neither
    command is clamped at 0 or Imax)."""
    return 0.5 * (np.asarray(icc_minus, float) - np.asarray(icc_plus, float))


def spin_angle(time: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """phi(t) = integral of the spin speed from the first sample (trapezoidal rule)."""
    dt = np.diff(time)
    return np.concatenate(([0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * dt)))


def whole_revolutions(time: np.ndarray, phi: np.ndarray) -> Window:
    """The last whole number of revolutions of the recording, as N samples with N h = n T (h the
    sample step, T the mean revolution time): N = round(n T / h)."""
    h = float(np.mean(np.diff(time)))
    omega = float((phi[-1] - phi[0]) / (time[-1] - time[0]))
    per_rev = 2 * math.pi / omega / h
    n_rev = int(math.floor(len(time) / per_rev + 1e-9))
    if n_rev < 1:
        raise ValueError(f"the recording ({len(time)} samples) holds no whole revolution ({per_rev:.1f} samples)")
    n = int(round(n_rev * per_rev))
    exact = abs(n - n_rev * per_rev) < 1e-6 * n
    return Window(len(time) - n, len(time), n_rev, omega, exact)


def harmonic(x: np.ndarray, phi: np.ndarray, k: int) -> complex:
    """X of x = Re(X e^{i k phi}): 2 mean(x e^{-i k phi}) over the window."""
    return complex(2.0 * np.mean(x * np.exp(-1j * k * phi)))


class Spectrum:
    """The DFT of x - mean(x) over the window (rectangular), its frequencies, and which bins are
    away from the probes' lines (`exclude`, Hz) and off the multiples of f_rot: computed once per
    signal, read by the sub-synchronous search and each noise estimate."""

    def __init__(self, x: np.ndarray, h: float, f_rot: float, exclude=()):
        x = np.asarray(x, float)
        self.n = len(x)
        self.X = np.fft.rfft(x - np.mean(x))
        self.f = np.fft.rfftfreq(self.n, d=h)
        self.df = self.f[1] - self.f[0] if len(self.f) > 1 else math.inf
        self.f_rot = f_rot
        self.away = _away_from(self.f, self.df, exclude)
        order = self.f / f_rot
        self.off_lines = (np.abs(order - np.round(order)) * f_rot > 1.5 * self.df) & self.away

    def strongest_subsynchronous(self, below: float = SUBSYNC_BELOW) -> tuple[float, float]:
        """See `strongest_subsynchronous`."""
        sel = np.flatnonzero((self.f > 0) & (self.f < below * self.f_rot) & self.away)
        if sel.size == 0:
            return 0.0, math.nan
        j = sel[np.argmax(np.abs(self.X[sel]))]
        return float(2.0 * abs(self.X[j]) / self.n), float(self.f[j] / self.f_rot)

    def line_noise(self, above: float = 3.5) -> float:
        """See `line_noise`."""
        return self._median_line((self.f > above * self.f_rot) & self.off_lines & (self.f < self.f[-1]))

    def band_noise(self, lo: float, hi: float) -> float:
        """See `band_noise`."""
        return self._median_line((self.f > lo * self.f_rot) & (self.f < hi * self.f_rot) & (self.f > 0) & self.off_lines)

    def _median_line(self, sel: np.ndarray) -> float:
        """The RMS amplitude of one line of white noise from the bins `sel`: |2 X_j / N|^2 is
        exponentially distributed, so its mean is the median over ln 2 (nan without bins)."""
        if not np.any(sel):
            return math.nan
        p = (2.0 * np.abs(self.X[sel]) / self.n) ** 2
        return float(math.sqrt(np.median(p) / math.log(2)))


def strongest_subsynchronous(x: np.ndarray, h: float, f_rot: float, below: float = SUBSYNC_BELOW,
                             exclude=()) -> tuple[float, float]:
    """(amplitude, frequency in orders) of the largest DFT line of x - mean(x) in 0 < f < below f_rot
    (rectangular window; amplitude 2 |X_j| / N), the bins within 1.5 lines of a frequency of
    `exclude` (Hz: the probes' lines) left out; (0, nan) when the band holds no bin."""
    return Spectrum(x, h, f_rot, exclude).strongest_subsynchronous(below)


def line_noise(x: np.ndarray, h: float, f_rot: float, above: float = 3.5, exclude=()) -> float:
    """The RMS amplitude of one DFT line of the noise: |2 X_j / N|^2 of white noise is exponentially
    distributed, so its mean is the median over ln 2; over the lines f > above f_rot that are not
    within 1.5 lines of a multiple of f_rot or of a frequency of `exclude` (Hz; nan when there are
    none)."""
    return Spectrum(x, h, f_rot, exclude).line_noise(above)


def band_noise(x: np.ndarray, h: float, f_rot: float, lo: float, hi: float, exclude=()) -> float:
    """The noise per DFT line near a line of interest, as `line_noise` but over the lines
    lo f_rot < f < hi f_rot (orders) that are not within 1.5 lines of a multiple of f_rot: the
    noise the loop leaves around the 1x, 2x, 3x lines and in the sub-synchronous band, which
    through the closed loop is not the white sensor noise above 3.5x (nan when the band holds
    no such line). The bins within 1.5 lines of a frequency of `exclude` (Hz) are left out too."""
    return Spectrum(x, h, f_rot, exclude).band_noise(lo, hi)


def subsync_rms(x: np.ndarray, h: float, f_rot: float, below: float = SUBSYNC_BELOW) -> float:
    """RMS of the components 0 < f < below * f_rot of x (rectangular window)."""
    X = np.fft.rfft(x - np.mean(x))
    f = np.fft.rfftfreq(len(x), d=h)
    sel = (f > 0) & (f < below * f_rot)
    return float(math.sqrt(np.sum(2.0 * np.abs(X[sel]) ** 2) / len(x) ** 2))


def mean_slope(x: np.ndarray, h: float, half: int) -> float:
    """(mean of the last `half` samples - mean of the first `half`) / ((len(x) - half) h): the slope of
    a ramp exactly; whole revolutions in each half take out every harmonic."""
    return float((np.mean(x[-half:]) - np.mean(x[:half])) / ((len(x) - half) * h))


PARITY_INPUT_PERIODS = 6
"""The parity model's lags of Y_s (0 to 6 hold periods): the computation delay, the derivative's
difference, a sampling offset's interpolation between communication points, and margin."""


def hold_period(i: np.ndarray) -> int:
    """The number of samples an output holds (a controller updating every m-th recorded sample):
    the most common distance between changes of `i`; 1 when it changes at every sample or never."""
    changes = np.flatnonzero(i[1:] != i[:-1])
    if changes.size < 2:
        return 1
    return int(np.bincount(np.diff(changes)).argmax())


def parity_residual(y: np.ndarray, i: np.ndarray, valid: np.ndarray | None = None, time: np.ndarray | None = None,
                    probe_freqs=()) -> float:
    """The controller's parity residual: RMS of the least-squares equation error of
    I*_k - I*_k-1 = sum_{j=0..nb} b_j Y_k-j + c, one model per phase k mod m of an output held m
    samples (`hold_period`; nb = `PARITY_INPUT_PERIODS` m), over the RMS step of Y,
    sqrt(mean (Y_k - Y_k-1)^2) (A/m; nan for a silent Y, or with fewer valid rows than twice the
    coefficients). Only the rows k whose I*_k and I*_k-1 are both `valid` (the commands
    unclamped, `unclamped`: a clamped command is not the law's output, and its anti-windup
    skips the sum) enter the fit.

    The paper's PID is such a law of the samples it reads (an integral sum and a finite
    difference; also with a sampling offset's interpolation between communication points): it
    fits exactly, residual 0 up to rounding, whatever its gains. An input error e_k = d_k (Y_k -
    Y_k-1) with d_k white and independent of Y (a sample taken at a jittered instant delta_k,
    d_k = delta_k / h, read on the line through the last two inputs; a lost sample, which reads
    the previous one again: d_k = -1 with probability p) leaves the residual B(z) e, of mean
    square sigma_d^2 |b|^2 mean(dY^2) (the lags of Y, independent of d, take none of it): the
    ratio is sigma_d |b|, whether dY is the sensor noise or a smooth motion.

    A probe on the channel (its frequencies `probe_freqs` in Hz, `time` the samples' times) adds a
    known sine to I*: the sine and cosine of each at t_k are two more columns of the model."""
    y, i = np.asarray(y, float), np.asarray(i, float)
    m = hold_period(i)
    nb = PARITY_INPUT_PERIODS * m
    n = len(y)
    dy = math.sqrt(float(np.mean(np.diff(y) ** 2))) if n > 1 else 0.0
    if dy == 0.0:
        return math.nan
    ok = np.ones(n, bool) if valid is None else np.asarray(valid, bool)
    rows = np.arange(nb + 1, n)
    rows = rows[ok[rows] & ok[rows - 1]]
    if rows.size < 2 * (nb + 2 + 2 * len(probe_freqs)) * m:
        return math.nan
    sq, count = 0.0, 0
    for phase in range(m):
        k = rows[rows % m == phase]
        sines = [g(2 * math.pi * fp * np.asarray(time, float)[k]) for fp in probe_freqs for g in (np.sin, np.cos)]
        A = np.column_stack([y[k - j] for j in range(nb + 1)] + [np.ones(k.size)] + sines)
        di = i[k] - i[k - 1]
        coef, *_ = np.linalg.lstsq(A, di, rcond=None)
        sq += float(np.sum((di - A @ coef) ** 2))
        count += k.size
    return math.sqrt(sq / count) / dy


def orbit_shape(Y: complex, Z: complex) -> dict:
    """The ellipse of (y, z) = Re((Y, Z) e^{i phi}) as a forward and a backward circle."""
    rf, rb = abs(Y + 1j * Z) / 2, abs(Y - 1j * Z) / 2
    major, minor = rf + rb, abs(rf - rb)
    return {"R_forward": rf, "R_backward": rb, "semi_major": major, "semi_minor": minor,
            "ellipticity": minor / major if major > 0 else float("nan"), "whirl": "forward" if rf >= rb else "backward"}


def count_touchdowns(counter: np.ndarray | None = None, contact: np.ndarray | None = None) -> int:
    """Contacts during the window: the increase of a touchdown counter, or else the rising edges
    of a contact flag (0/1)."""
    if counter is not None:
        return int(round(float(counter[-1]) - float(counter[0])))
    if contact is None:
        raise ValueError("count_touchdowns needs a counter or a contact flag")
    c = np.asarray(contact) > 0.5
    return int(np.count_nonzero(c[1:] & ~c[:-1]))


def axis_signals(channels: Mapping[str, np.ndarray], axis: str) -> dict[str, np.ndarray]:
    """{"Ys": ..., "I": ...} of the axis `<b>.<ax>` from the recorded channels present."""
    out = {}
    if f"{axis}.Ys" in channels:
        out["Ys"] = np.asarray(channels[f"{axis}.Ys"], float)
    if f"{axis}.Icc_plus" in channels and f"{axis}.Icc_minus" in channels:
        out["I"] = control_current(channels[f"{axis}.Icc_plus"], channels[f"{axis}.Icc_minus"])
    return out


def extract(time: np.ndarray, channels: Mapping[str, np.ndarray], bearings: Mapping[str, str | None],
            probes=()) -> tuple[dict, Window]:
    """The features of a steady recording: `time` (s), the channels by FMU variable name
    (`spin.speed` or `spin.angle` needed), `bearings` {radial bearing: its nearest retainer or
    None}, the `probes` (`Probe`) the controller ran during the recording. Returns ({feature name:
    value}, the window)."""
    time = np.asarray(time, float)
    if "spin.angle" in channels:
        phi_all = np.asarray(channels["spin.angle"], float)
    else:
        phi_all = spin_angle(time, np.asarray(channels["spin.speed"], float))
    w = whole_revolutions(time, phi_all)
    sel = slice(w.start, w.end)
    phi = phi_all[sel]
    h = float(np.mean(np.diff(time[sel])))
    f_rot = w.omega / (2 * math.pi)
    half = int(round((w.revolutions // 2) * (w.end - w.start) / w.revolutions))
    t_win = time[sel]
    lines = probe_lines(probes, f_rot)
    exclude = [f for _, f in lines]
    fit = _line_fit(phi, t_win, f_rot, lines)
    out: dict = {}
    for b, retainer in bearings.items():
        ones = {}
        for ax in ("y", "z"):
            sig = axis_signals(channels, f"{b}.{ax}")
            comp = {}
            for name, x in sig.items():
                unit, scale = SIGNALS[name]
                harmonics = _harmonics(x[sel], fit)
                x = _without_probe_lines(x[sel], fit)
                p = f"{b}.{ax}.{name}"
                out[f"{p}_mean_{unit}"] = float(np.mean(x)) * scale
                for k in HARMONICS:
                    X = harmonics[k]
                    comp[(name, k)] = X
                    out[f"{p}_{k}x_amp_{unit}"] = abs(X) * scale
                    out[f"{p}_{k}x_phase_deg"] = math.degrees(np.angle(X))
                spectrum = Spectrum(x, h, f_rot, exclude)
                amp, order = spectrum.strongest_subsynchronous()
                out[f"{p}_sub_amp_{unit}"] = amp * scale
                out[f"{p}_sub_order"] = order
                out[f"{p}_noise_{unit}"] = spectrum.line_noise() * scale
                for k in HARMONICS:
                    out[f"{p}_{k}x_noise_{unit}"] = spectrum.band_noise(k - 0.5, k + 0.5) * scale
                out[f"{p}_sub_noise_{unit}"] = spectrum.band_noise(0.0, SUBSYNC_BELOW) * scale
                for key, v in _probe_features(spectrum, harmonics["probes"], lines).items():
                    out[f"{p}_{key}_{unit}"] = v * scale
                out[f"{p}_slope_{unit}_s"] = mean_slope(x, h, half) * scale if half > 0 else math.nan
            if ("Ys", 1) in comp and ("I", 1) in comp:
                Y1, I1 = comp[("Ys", 1)], comp[("I", 1)]
                ratio = I1 / Y1 if abs(Y1) > 0 else complex(math.nan, math.nan)
                out[f"{b}.{ax}.I_Ys_1x_gain"] = abs(ratio)
                out[f"{b}.{ax}.I_Ys_1x_phase_deg"] = math.degrees(np.angle(ratio))
                valid = unclamped(channels[f"{b}.{ax}.Icc_plus"][sel], channels[f"{b}.{ax}.Icc_minus"][sel])
                own = [pr.frequency for pr in probes if pr.axis == f"{b}.{ax}"]
                out[f"{b}.{ax}.I_Ys_residual"] = (parity_residual(sig["Ys"][sel], sig["I"][sel], valid, t_win, own) / abs(ratio)
                                                  if abs(ratio) > 0 else math.nan)
            if ("Ys", 1) in comp:
                ones[ax] = comp[("Ys", 1)]
            for side in ("plus", "minus"):
                coil = channels.get(f"{b}.{ax}.{side}.current")
                if coil is not None:
                    xc = np.asarray(coil, float)[sel]
                    xc = _without_probe_lines(xc, fit)
                    out[f"{b}.{ax}.Icoil_{side}_mean_A"] = float(np.mean(xc))
        if len(ones) == 2:
            o = orbit_shape(ones["y"], ones["z"])
            out[f"{b}.orbit_major_um"] = o["semi_major"] * 1e6
            out[f"{b}.orbit_minor_um"] = o["semi_minor"] * 1e6
            out[f"{b}.orbit_ellipticity"] = o["ellipticity"]
            out[f"{b}.orbit_direction"] = 1.0 if o["whirl"] == "forward" else -1.0
        if retainer is not None:
            counter, contact = channels.get(f"{retainer}.touchdowns"), channels.get(f"{retainer}.contact")
            if counter is not None or contact is not None:
                out[f"{b}.touchdown_count"] = float(count_touchdowns(
                    None if counter is None else np.asarray(counter)[sel], None if contact is None else np.asarray(contact)[sel]))
            if contact is not None:
                out[f"{b}.contact_share"] = float(np.mean(np.asarray(contact, float)[sel] > 0.5))
    out["speed_rpm"] = w.omega * 30 / math.pi
    return out, w


class HarmonicLines:
    """The harmonics of a window of whole revolutions without probes: the DFT lines
    X_k = 2 mean(x e^{-i k phi}) (`harmonic`, exact), their carriers computed once per window."""

    def __init__(self, phi: np.ndarray):
        self.carriers = np.exp(-1j * np.outer(HARMONICS, np.asarray(phi, float))) * (2.0 / len(phi))

    def amplitudes(self, x: np.ndarray) -> np.ndarray:
        return self.carriers @ np.asarray(x, float)

    def without_lines(self, x: np.ndarray, first: int) -> np.ndarray:
        return np.array(x, float)


def _harmonics(x: np.ndarray, fit: "LineFit | HarmonicLines") -> dict:
    """{k: X_k for the harmonics, "probes": the probe lines' amplitudes} (`_line_fit`)."""
    X = fit.amplitudes(x)
    return {**{k: X[n] for n, k in enumerate(HARMONICS)}, "probes": X[len(HARMONICS):]}


def _line_fit(phi: np.ndarray, t: np.ndarray, f_rot: float, lines) -> "LineFit | HarmonicLines":
    """The window's lines: without probes the harmonics' DFT lines (`HarmonicLines`); with probes
    the harmonics (on k phi) and the probes' lines (on 2 pi f t) fitted together (`LineFit`)."""
    if not lines:
        return HarmonicLines(phi)
    phases = [k * phi for k in HARMONICS] + [2 * math.pi * f * t for _, f in lines]
    freqs = [k * f_rot for k in HARMONICS] + [f for _, f in lines]
    return LineFit(t, phases, freqs)


def _without_probe_lines(x: np.ndarray, fit: "LineFit | HarmonicLines") -> np.ndarray:
    """x less its fitted probe lines and sidebands: the mean, the slope, the sub-synchronous line
    and the noise of what the probes leave (a sine over a window that is not a whole number of its
    periods has a mean, and its DFT leaks into every bin)."""
    return fit.without_lines(x, len(HARMONICS))


PROBE_NOISE_BAND = 0.25
"""The noise around a probe's line is taken over f_p +- this fraction of f_rot."""


def _probe_features(spectrum: Spectrum, X: np.ndarray, lines) -> dict:
    """Per line of `lines` (`probe_lines`): `<stem>_amp`, its amplitude (nan if it cannot be
    fitted), and `<stem>_noise`, the noise per line around it (`band_noise` over
    f +- PROBE_NOISE_BAND f_rot, the line's own neighbourhood); in the signal's SI unit."""
    out = {}
    f_rot = spectrum.f_rot
    for (stem, f), Xj in zip(lines, X):
        out[f"{stem}_amp"] = float(abs(Xj))
        out[f"{stem}_noise"] = spectrum.band_noise(max(0.0, f / f_rot - PROBE_NOISE_BAND), f / f_rot + PROBE_NOISE_BAND)
    return out


def nearest_retainers(machine) -> dict[str, str | None]:
    """{radial bearing: the retainer nearest to it along the rotor (None without retainers)} of a
    `rotoramb.scenarios.common.Machine`."""
    from .scenarios.common import quantity

    pos = {r["name"]: float(quantity(r["position"])) for r in machine.raw.get("retainer", [])}
    return {b.name: (min(pos, key=lambda n: abs(pos[n] - b.position)) if pos else None) for b in machine.radial}
