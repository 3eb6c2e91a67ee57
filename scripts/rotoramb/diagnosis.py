"""Diagnosis of a recording against a campaign database (docs/diagnosis.md).

The database is a campaign's table (`signatures.parquet`): per case its operating point (speed,
loads), its fault (label, kind, target, severity) and its measurable features
(`rotoramb.features`). A recording's features are compared with every case's:

- **Feature space** (`feature_space`). Per axis Y_s's mean, its 1x, 2x, 3x and sub-synchronous
  amplitudes as log10(a + a0) (`Classifier.resolutions`) and its noise; of I* = C(z) Y_s only what
  the controller C does not fix from Y_s: its mean, and C's response at 1x (gain, phase) and over
  the noise band (`I_Ys_noise_gain`); per bearing the signed ellipticity and the touchdowns. No
  absolute phase (no keyphasor is assumed).
- **Templates.** Per hypothesis (fault label, target) and load level, at each severity level,
  the template at the recording's speed: linear between the two bracketing database speeds (the
  nearest within `SPEED_TOLERANCE` outside the grid), as this recording would measure the
  noise-free database case (`Classifier.template`).
- **Scatter.** sigma_j^2 = floor_j^2 + n_j^2 + s_j^2 + s_hj^2: floor_j the model's tolerance of
  what the database does not model (`FLOORS`, `OFFSET_FLOORS`, `MEAN_TOLERANCE`); n_j the
  recording's noise in the feature (`Classifier.noise_sigma`); s_j the RMS leave-one-out error of
  predicting each healthy case at an interior speed from its two neighbours (over the load
  levels); s_hj the same over the hypothesis's own cases.
- **Likelihood.** Gaussian with diagonal covariance over the features that both the recording and
  the database's healthy cases have: -log L = chi2 / 2 + sum_j log sigma_j (up to a constant).
  The severity is fitted between neighbouring levels (`_best_on_segments`), the healthy template
  being every kind's no-fault level, not across the kind's no-fault value; the load level is the
  best one (profile likelihood over the unknown load).
- **Detect, then isolate** (`_decide`). Healthy unless rejected at DETECTION_ALPHA by the omnibus
  chi-square or by the likelihood ratio of the best fault; rejected, the fault hypotheses are
  ranked by their posterior among themselves with equal priors.
- **Out of distribution.** When the best hypothesis's chi2 exceeds the chi-square quantile
  1 - `OOD_ALPHA` for the number of features (Wilson-Hilferty), no hypothesis fits: the verdict
  says so and names the closest one instead of scoring it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from statistics import NormalDist

import numpy as np
import pandas as pd

from . import features as feats
from .campaign.spec import FAULT_KINDS
from .recording import Layout, Recording, RecordingError, validate

SPEED_TOLERANCE = 0.05
"""How far outside the database's speed grid a recording may be (relative), matched to the
nearest grid speed."""
OOD_ALPHA = 1e-3
"""No hypothesis fits when the best one's chi2 exceeds the chi-square quantile 1 - OOD_ALPHA."""
DETECTION_ALPHA = 0.01
"""The detection step's false-alarm level: a healthy machine is called faulty with this
probability (`_decide`)."""
NOISE_LINES = 3.0
"""a0 >= NOISE_LINES x the recording's noise per DFT line."""
RESOLUTION = {"Ys": 1e-4, "I": 1e-4}
"""Amplitude resolution a0 relative to the magnet gap S0 (Y_s) and to the bias current I0 (I*)."""
NOISE_RESOLUTION = 1e-6
"""The noise features' resolution relative to the magnet gap S0."""
AMPLITUDES = ("amp1", "amp2", "amp3", "sub", "probe", "probe_sb")
"""The amplitude kinds: the harmonics, the strongest sub-synchronous line, a probe's line and its
sidebands (`features.probe_lines`)."""
FLOORS = {"mean": 1.0, "slope": 1.0, "amp1": 0.04, "amp2": 0.04, "amp3": 0.04, "sub": 0.15, "probe": 0.04, "probe_sb": 0.04, "noise": 0.0,
          "gain": 0.001, "phase": 0.05, "noise_gain": 0.0, "residual": 0.05, "ellipticity": 0.05, "touchdowns": 0.1,
          "contact": 0.05}
"""The model's tolerance per feature type: means in units of a0, slopes in units of a0 per window,
log10 amplitudes, gains and parity residuals in decades, phases in degrees, ellipticity,
log10(1 + touchdowns), the contact share (a fraction of the window)."""
RESIDUAL_RESOLUTION = 1e-3
"""The parity residual's resolution (`features.parity_residual` relative to the 1x gain): a
healthy controller's residual is rounding, 1e-13 with noise and up to 1e-5 for a noise-free
database case (the least squares then meet nearly collinear columns); a 5 us jitter at
T2 = 100 us is about 1 on both machines."""
RAMP_KINDS = ("sensor_drift",)
"""The fault kinds whose slope is the fault itself (a drift's rate: its severity, exact)."""
MIRRORED_KINDS = ("supply_drop", "current_limit", "axis_failure", "sensor_dead")
"""The fault kinds that take an axis's centring force and leave the rest of the machine as it was,
symmetric in that axis: the supply too low for the bias, the current limit below it, no force, a
dead sensor (`Classifier._mirrored`). A lost coil is not: the remaining magnet pulls one way."""
SLOPE_TRANSIENT = 1.0
"""Of any other fault, the slopes' tolerance is this fraction of their own size (RMS over the
hypothesis's database cases): after the fault's onset the machine settles towards its new static
state along its slowest closed-loop poles (the integral action's), and how far it has to go and
how fast, the machine's scatter changes (development seed 20261221: an axis failure's or a lost
coil's slopes on variants differed from the database's by their own size, sign included)."""
OFFSET_FLOORS = {"gain": 0.003, "phase": 0.3}
"""The 1x response's tolerance at a bearing sampled between the communication points (a
`sampling_offset`): its controller takes the line through the last two inputs, off by
O(Y'' h^2), so I*/Y_s depends on the signal too, not on the controller alone."""
L0_TOLERANCE = 0.05
"""The magnets' inductance L0 as known: within +-5% of the machine file's."""
MEAN_TOLERANCE = {"Ys": L0_TOLERANCE / math.sqrt(3), "I": L0_TOLERANCE / math.sqrt(3)}
"""The relative tolerance of a mean, per signal: a static deflection or current under a load
scales with the magnets' force constants, so with L0; the standard deviation of a uniform
+-L0_TOLERANCE (the development runs measured 2.0-2.5% on the loaded axes of both machines)."""
NEUTRAL_REACH = 0.25
"""A fault hypothesis reaches from its kind's smallest level towards the no-fault value by this
fraction of the distance (the healthy template is the no-fault end of that segment): the
database's range, as the blind test draws it (a side with one level: within a quarter of its
distance to the no-fault value). A smaller fault is below what the database is built to detect;
letting it in would let every kind's first segment fit the machine's own scatter, and a blend of
a severe fault's template with the healthy one far from either is no machine at all."""
EXTRAPOLATION = 0.25
"""How far beyond its outermost level a kind's severity is fitted, in units of the last segment
(the segment from the no-fault value for a side with one level)."""
NOISE_ESTIMATE = 0.02
"""The scatter of a noise-per-line estimate in decades."""
HEALTHY = "healthy"


class DatabaseError(ValueError):
    pass


@dataclass(frozen=True)
class Feature:
    """One coordinate of the feature space: the table column, how it is mapped, its signal."""

    column: str
    kind: str  # mean, amp, gain, phase, ellipticity, touchdowns
    signal: str | None = None
    bearing: str | None = None


def feature_space(layout: Layout, columns) -> list[Feature]:
    """The features of the layout that `columns` (a recording's or the database's) hold.

    I* is the controller's output, I* = C(z) Y_s for its (linear, sampled) law C: every line of
    I* is C at that line's frequency times the line of Y_s, so the amplitudes of I* repeat those
    of Y_s. Of I* the space takes only what C does not fix from Y_s: its mean and slope (the
    integral's static current, the bearing's static force), the controller's response itself, at
    1x (gain, phase) and over the noise band (`I_Ys_noise_gain`), and what no such law explains
    (`I_Ys_residual`)."""
    have = set(columns)
    out = []
    for b in layout.bearings:
        for ax in ("y", "z"):
            p = f"{b}.{ax}"
            out.append(Feature(f"{p}.Ys_mean_um", "mean", "Ys", b))
            out += [Feature(f"{p}.Ys_{k}x_amp_um", f"amp{k}", "Ys", b) for k in feats.HARMONICS]
            out.append(Feature(f"{p}.Ys_sub_amp_um", "sub", "Ys", b))
            n = 1
            while f"{p}.Ys_probe{n}_amp_um" in have:  # the probes, numbered from 1 (`features.probes_of`)
                out.append(Feature(f"{p}.Ys_probe{n}_amp_um", "probe", "Ys", b))
                out += [Feature(f"{p}.Ys_probe{n}_sb{k}{side}_amp_um", "probe_sb", "Ys", b) for k in feats.SIDEBANDS for side in "mp"]
                n += 1
            out.append(Feature(f"{p}.Ys_noise_um", "noise", "Ys", b))
            out.append(Feature(f"{p}.Ys_slope_um_s", "slope", "Ys", b))
            out.append(Feature(f"{p}.I_mean_A", "mean", "I", b))
            out += [Feature(f"{p}.Icoil_{side}_mean_A", "mean", "I", b) for side in ("plus", "minus")]
            out.append(Feature(f"{p}.I_slope_A_s", "slope", "I", b))
            out.append(Feature(f"{p}.I_Ys_1x_gain", "gain", None, b))
            out.append(Feature(f"{p}.I_Ys_1x_phase_deg", "phase", None, b))
            out.append(Feature(f"{p}.{NOISE_GAIN}", "noise_gain", None, b))
            out.append(Feature(f"{p}.I_Ys_residual", "residual", None, b))
        out.append(Feature(f"{b}.orbit_ellipticity", "ellipticity", None, b))
        # The contact share where it is recorded, else the count: a rotor resting on its retainer
        # chatters under sensor noise, which a noise-free database case cannot count.
        if f"{b}.contact_share" in have:
            out.append(Feature(f"{b}.contact_share", "contact", None, b))
        else:
            out.append(Feature(f"{b}.touchdown_count", "touchdowns", None, b))
    return [f for f in out if f.column in have]


LOGGED = (*AMPLITUDES, "noise", "gain", "noise_gain", "residual", "touchdowns")
"""The feature kinds held as log10 of a value (`Classifier.template`)."""
NOISE_GAIN = "I_Ys_noise_gain"
"""The derived feature I*'s noise per line over Y_s's (A/um): the controller's gain over the
noise band."""


def with_derived(values):
    """`values` (a feature dict or the database's table) with the derived `<b>.<ax>.I_Ys_noise_gain`
    beside every pair of `<b>.<ax>.I_noise_A` and `<b>.<ax>.Ys_noise_um`."""
    keys = list(values.keys()) if isinstance(values, dict) else list(values.columns)
    for k in keys:
        if k.endswith(".Ys_noise_um"):
            axis = k[:-len(".Ys_noise_um")]
            i = f"{axis}.I_noise_A"
            if i in keys:
                with np.errstate(divide="ignore", invalid="ignore"):
                    values[f"{axis}.{NOISE_GAIN}"] = np.divide(values[i], values[k])  # nan for a dead sensor's 0 / 0
    return values


@dataclass
class Database:
    table: pd.DataFrame
    """The ok cases."""
    loads: list[str]
    machine_file: Path
    name: str
    levels: dict = field(default_factory=dict)
    """(fault, target) -> the sorted severities."""
    probes: tuple = ()
    """The controller's sine generators every case ran with (`features.probes_of` of the
    campaign's start values): a recording to diagnose is taken with the same."""

    @classmethod
    def load(cls, folder: str | Path, machine: str | Path | None = None) -> "Database":
        folder = Path(folder)
        table_file, summary_file = folder / "signatures.parquet", folder / "campaign.json"
        for f in (table_file, summary_file):
            if not f.is_file():
                raise DatabaseError(f"{folder}: not a campaign output (no {f.name}); run scripts/campaign first")
        summary = json.loads(summary_file.read_text())
        df = pd.read_parquet(table_file)
        df = with_derived(df[df["status"] == "ok"].reset_index(drop=True).copy())
        if df.empty:
            raise DatabaseError(f"{folder}: the campaign has no finished case")
        if not (df["kind"] == HEALTHY).any():
            raise DatabaseError(f"{folder}: the campaign has no healthy case")
        cols = list(df.columns)
        loads = cols[cols.index("speed_rpm") + 1:cols.index("fault")]
        machine_file = Path(machine) if machine else Path(summary["machine"])
        if not machine_file.is_file():
            raise DatabaseError(f"no machine file {machine_file} (give --machine)")
        levels = {k: sorted(set(g["severity"])) for k, g in df.groupby(["fault", "target"])}
        probes = feats.probes_of(summary.get("settings", {}).get("parameters", {}))
        return cls(df, loads, machine_file, summary.get("campaign", folder.name), levels, probes)


@dataclass
class Diagnosis:
    hypotheses: list[dict]
    """Best first: fault, kind, target, severity, score, chi2, load."""
    fits: bool
    chi2_threshold: float
    n_features: int
    speed_rpm: float
    features: dict
    sigma: dict
    closest: dict
    templates: dict = field(default_factory=dict)
    """{"best": the best hypothesis's template, "healthy": the healthy one's}, in feature space."""
    nearby: np.ndarray | None = None
    """The database's cases at the grid speed nearest to the recording's, in feature space."""
    detection: dict = field(default_factory=dict)
    """The detection step (`_decide`): detected, healthy_chi2, threshold, alpha."""

    def to_json(self) -> dict:
        keys = ("fault", "target", "severity", "score")
        out = {"hypotheses": [{k: h[k] for k in keys} for h in self.hypotheses] if self.fits else [],
               "fits": self.fits, "detection": self.detection, "speed_rpm": self.speed_rpm, "n_features": self.n_features,
               "chi2_threshold": self.chi2_threshold, "closest": {**{k: self.closest[k] for k in keys}, "chi2": self.closest["chi2"]}}
        if not self.fits:
            out["verdict"] = "no hypothesis fits"
        return out


def chi2_quantile(p: float, df: int) -> float:
    """The p quantile of the chi-square distribution with df degrees of freedom (Wilson and
    Hilferty's cube-root normal approximation, 1931; relative error below 1% for df >= 3 and
    p <= 0.999)."""
    z = NormalDist().inv_cdf(p)
    a = 2.0 / (9.0 * df)
    return df * (1.0 - a + z * math.sqrt(a)) ** 3


class Classifier:
    """The database's templates in the feature space of one recording."""

    def __init__(self, db: Database, layout: Layout, machine):
        self.db = db
        self.layout = layout
        self.machine = machine

    def resolutions(self, measured: dict) -> dict[tuple[str, str], float]:
        """a0 per (bearing, signal) in the feature's unit: the signal's resolution (`RESOLUTION`),
        at least NOISE_LINES noise lines of the recording; for I*, at least the image of Y_s's a0
        through the bearing's 1x gain |I*/Y_s| (the sensor's resolution as the controller passes it
        on)."""
        out = {}
        for b in self.machine.radial:
            for s, (unit, scale) in feats.SIGNALS.items():
                base = RESOLUTION[s] * (b.magnet.S0 if s == "Ys" else b.magnet.I0) * scale
                noise = [measured.get(f"{b.name}.{ax}.{s}_noise_{unit}", math.nan) for ax in ("y", "z")]
                out[(b.name, s)] = max([base] + [NOISE_LINES * n for n in noise if np.isfinite(n)])
            gains = [measured.get(f"{b.name}.{ax}.I_Ys_1x_gain", math.nan) for ax in ("y", "z")]
            gains = [g for g in gains if np.isfinite(g)]
            if gains:
                out[(b.name, "I")] = max(out[(b.name, "I")], float(np.median(gains)) * out[(b.name, "Ys")] * 1e-6)
        return out

    def noise_floor(self, measured: dict) -> dict[str, float]:
        """The recording's common noise per DFT line of each signal (Ys, I): the median over its
        axes. The sensors of a machine are alike and a fault acts on one axis, so the median is
        the noise a database case, run without noise, would show in this recording."""
        out = {}
        for s, (unit, _) in feats.SIGNALS.items():
            v = [measured.get(f"{b.name}.{ax}.{s}_noise_{unit}", math.nan) for b in self.machine.radial for ax in ("y", "z")]
            v = [x for x in v if np.isfinite(x)]
            out[s] = float(np.median(v)) if v else 0.0
        return out

    @staticmethod
    def local_noise(space: list[Feature], measured: dict) -> dict[str, float]:
        """Per amplitude feature, the recording's noise per line around it: the axis's
        `_<k>x_noise` or `_sub_noise` (the loop's noise there), else its noise above 3.5x; 0
        when neither is there."""
        out = {}
        for f in space:
            if f.kind not in AMPLITUDES:
                continue
            unit = feats.SIGNALS[f.signal][0]
            stem = f.column[:-len(f"_amp_{unit}")]
            axis = f.column.rsplit(".", 1)[0]
            for key in (f"{stem}_noise_{unit}", f"{axis}.{f.signal}_noise_{unit}"):
                v = measured.get(key, math.nan)
                if np.isfinite(v):
                    out[f.column] = float(v)
                    break
            else:
                out[f.column] = 0.0
        return out

    def noise_resolution(self, f: Feature) -> float:
        """The smallest noise per line the noise features resolve: NOISE_RESOLUTION of the bearing's
        magnet gap S0 (um)."""
        b = next(b for b in self.machine.radial if b.name == f.bearing)
        return NOISE_RESOLUTION * b.magnet.S0 * 1e6

    @staticmethod
    def lines(f: Feature, revolutions: int) -> float:
        """The number of DFT lines an amplitude is the largest of: 1 for a harmonic or a probe's
        line, the sub-synchronous band's lines for `_sub_amp`."""
        return max(1.0, math.ceil(feats.SUBSYNC_BELOW * revolutions) - 1.0) if f.kind == "sub" else 1.0

    def tapered(self, f: Feature) -> bool:
        """Whether the feature's lines are fitted with the Hann taper (`features.LineFit`):
        the probes' lines, and the harmonics of a database run with probes."""
        return f.kind in ("probe", "probe_sb") or (bool(self.db.probes) and f.kind in ("amp1", "amp2", "amp3"))

    def noise_power(self, f: Feature, revolutions: int) -> float:
        """The mean of the noise's |amplitude|^2 an amplitude feature collects, in units of the
        noise per line squared: H_M = sum 1/k for the largest of M lines (`lines`); times
        `features.TAPER_NOISE_POWER` for a tapered fit (`tapered`)."""
        power = float(np.sum(1.0 / np.arange(1, int(self.lines(f, revolutions)) + 1)))
        return power * (feats.TAPER_NOISE_POWER if self.tapered(f) else 1.0)

    def template(self, f: Feature, table: pd.DataFrame, a0: dict, floor: dict, local: dict, revolutions: int) -> np.ndarray:
        """The database's cases in the feature space as this recording would measure them: a
        database case runs without noise, so an amplitude is taken with the recording's noise
        per line around it, eps (`local_noise`), as sqrt(a^2 + eps^2 H_M), H_M = sum 1/k for k <= M
        the mean of the largest of M unit exponentials (the lines' |2 X / N|^2 of noise); the noise
        above 3.5x as hypot(noise, eps0) with eps0 the recording's common noise floor
        (`noise_floor`), unless the case's signal is exactly silent (a dead sensor); the noise
        gain as the ratio of the two signals' such noises."""
        v = table[f.column].to_numpy(float) if f.column in table else None
        if f.kind in AMPLITUDES:
            eps = local[f.column]
            h = self.noise_power(f, revolutions)
            return np.log10(np.sqrt(v ** 2 + eps ** 2 * h) + a0[(f.bearing, f.signal)])
        if f.kind == "noise":
            # A signal that is exactly silent (a dead sensor reads 0) carries no noise either.
            return np.log10(np.where(v > 0, np.hypot(v, floor["Ys"]), v) + self.noise_resolution(f))
        if f.kind == "noise_gain":
            axis = f.column[:-len(NOISE_GAIN) - 1]
            i, y = table[f"{axis}.I_noise_A"].to_numpy(float), table[f"{axis}.Ys_noise_um"].to_numpy(float)
            return np.log10(np.hypot(i, floor["I"]) / (np.hypot(y, floor["Ys"]) + self.noise_resolution(f)))
        if f.kind == "residual":
            return np.log10(v + RESIDUAL_RESOLUTION)
        return self._common(f, v, _directions(f, table))

    def measured(self, f: Feature, measured: dict, a0: dict) -> float:
        """The recording's value of the feature in the feature space."""
        v = np.array([measured[f.column]], float)
        if f.kind in AMPLITUDES:
            return float(np.log10(v + a0[(f.bearing, f.signal)])[0])
        if f.kind == "noise":
            return float(np.log10(v + self.noise_resolution(f))[0])
        if f.kind == "noise_gain":
            axis = f.column[:-len(NOISE_GAIN) - 1]
            return float(math.log10(measured[f"{axis}.I_noise_A"] / (measured[f"{axis}.Ys_noise_um"] + self.noise_resolution(f))))
        if f.kind == "residual":
            return float(math.log10(v[0] + RESIDUAL_RESOLUTION))
        return float(self._common(f, v, _directions(f, measured))[0])

    @staticmethod
    def _common(f: Feature, v: np.ndarray, direction: np.ndarray | None) -> np.ndarray:
        if f.kind == "gain":
            return np.log10(v)
        if f.kind == "touchdowns":
            return np.log10(1.0 + v)
        if f.kind == "ellipticity" and direction is not None:
            return v * direction
        return v

    def noise_sigma(self, f: Feature, measured: dict, a0: dict, local: dict, duration: float) -> float:
        """The recording's noise in the feature. A line of amplitude a with complex noise of mean
        power eps^2 scatters by eps / sqrt(2) in amplitude (its radial part; Rayleigh's 0.46 eps
        without a line), so a log amplitude by eps / (sqrt(2) (a + a0) ln 10), eps the noise per
        line around it (`local_noise`). A mean (the DC line, real) by eps / 2 with eps the noise
        per line of the sub-synchronous band, the nearest to DC; a slope, the difference of the
        two half-windows' means over half the window's `duration` T, by 2 eps / T (white noise
        of variance s^2 over N samples: the difference scatters by 2 s / sqrt(N), which is
        eps). A line fitted with the Hann taper (`tapered`) by sqrt(`features.TAPER_NOISE_POWER`)
        times as much. The 1x response I*/Y_s by the relative noise of the Y_s line, eps / |Y_s,1| with eps the noise above 3.5x (the loop's
        noise near 1x is in I* as C makes it of the one in Y_s, so it leaves the ratio), as an
        angle in degrees or in decades. A noise by the estimator's scatter (`NOISE_ESTIMATE`)."""
        axis = f.column.rsplit(".", 1)[0]
        if f.kind in AMPLITUDES:
            eps = local[f.column] * (math.sqrt(feats.TAPER_NOISE_POWER) if self.tapered(f) else 1.0)
            return float(eps / (math.sqrt(2) * (measured[f.column] + a0[(f.bearing, f.signal)]) * math.log(10)))
        if f.kind in ("mean", "slope"):
            eps = float(measured.get(f"{axis}.{f.signal}_sub_noise_{feats.SIGNALS[f.signal][0]}", math.nan))
            if not np.isfinite(eps):
                return 0.0
            return eps / 2 if f.kind == "mean" else 2.0 * eps / duration
        if f.kind in ("gain", "phase"):
            eps = measured.get(f"{axis}.Ys_noise_um", math.nan)
            y1 = measured.get(f"{axis}.Ys_1x_amp_um", math.nan)
            if not (np.isfinite(eps) and np.isfinite(y1) and y1 > 0):
                return 0.0
            rel = eps / y1
            return math.degrees(rel) if f.kind == "phase" else rel / math.log(10)
        if f.kind == "noise":
            return NOISE_ESTIMATE
        if f.kind == "noise_gain":
            return math.sqrt(2) * NOISE_ESTIMATE
        return 0.0

    def floor(self, f: Feature, a0: dict, value: float, duration: float) -> float:
        """The model's tolerance of the feature (`FLOORS`); for a mean, a0 and MEAN_TOLERANCE of the
        recording's value in quadrature; for a slope likewise, with a0 over the window's
        `duration`."""
        if f.kind in ("mean", "slope"):
            per = 1.0 if f.kind == "mean" else duration
            return math.hypot(FLOORS[f.kind] * a0[(f.bearing, f.signal)] / per, MEAN_TOLERANCE[f.signal] * value)
        if f.kind in OFFSET_FLOORS and any(b.name == f.bearing and b.t0 for b in self.machine.radial):
            return OFFSET_FLOORS[f.kind]
        return FLOORS[f.kind]

    def space(self, measured: dict) -> list[Feature]:
        """The features of the recording that the database's healthy cases have."""
        table = self.db.table
        healthy = table["kind"] == HEALTHY
        out = []
        for f in feature_space(self.layout, measured):
            if f.column not in table.columns or not np.isfinite(measured[f.column]):
                continue
            if f.kind == "noise_gain" and not all(np.isfinite(measured[f.column[:-len(NOISE_GAIN)] + c]) for c in ("I_noise_A", "Ys_noise_um")):
                continue
            if table.loc[healthy, f.column].notna().all():
                out.append(f)
        return out

    def diagnose(self, measured: dict, revolutions: int) -> Diagnosis:
        db = self.db
        measured = with_derived(dict(measured))
        space = self.space(measured)
        if not space:
            raise RecordingError("the recording has no feature that the database has")
        a0 = self.resolutions(measured)
        floor_noise = self.noise_floor(measured)
        local = self.local_noise(space, measured)
        X = np.column_stack([self.template(f, db.table, a0, floor_noise, local, revolutions) for f in space])
        x = np.array([self.measured(f, measured, a0) for f in space])
        speed = float(measured["speed_rpm"])
        duration = revolutions * 60.0 / speed
        noise_sigma = np.array([self.noise_sigma(f, measured, a0, local, duration) for f in space])
        phase = np.array([f.kind == "phase" for f in space])
        slopes = np.array([f.kind == "slope" for f in space])
        logged = np.array([f.kind in LOGGED for f in space])
        base = np.sqrt(np.array([self.floor(f, a0, measured[f.column], duration) for f in space]) ** 2
                       + self._healthy_scatter(X, phase) ** 2 + noise_sigma ** 2)
        best: dict[tuple, dict] = {}
        mus: dict[tuple, np.ndarray] = {}
        sigmas_of: dict[tuple, np.ndarray] = {}
        reached = False
        healthy_at = self._healthy_templates(X, speed, phase)
        chi2_common: dict[tuple, float] = {}
        """Per hypothesis its best chi2 with the healthy scatter alone (`base`): the detection's
        likelihood ratio compares every hypothesis under the same sigma."""
        for key, g in db.table.groupby(["fault", "kind", "target", *db.loads], sort=False):
            params = dict(zip(["fault", "kind", "target", *db.loads], key))
            Xh = self._mirrored(X, g, params, space, x)
            levels, frames = [], []
            for sev, gl in g.groupby("severity", sort=True):
                frames.append(gl)
                mu = _interpolate(gl["speed_rpm"].to_numpy(), Xh[gl.index.to_numpy()], speed, phase)
                if mu is not None:
                    levels.append((float(sev), mu))
            reached = reached or bool(levels)
            if not levels:
                continue
            kind = FAULT_KINDS.get(params["kind"])
            neutral = kind.neutral if kind and params["kind"] != HEALTHY else None
            own = [s for s, _ in levels]
            healthy_mu = healthy_at.get(tuple(params[k] for k in db.loads))
            if neutral is not None and healthy_mu is not None and neutral not in own:
                levels = sorted(levels + [(float(neutral), healthy_mu)], key=lambda lv: lv[0])
            sigma = np.sqrt(base ** 2 + _loo_rms(frames, Xh, phase) ** 2 + self._transient(params["kind"], g, Xh, slopes) ** 2)
            log_norm = float(np.sum(np.log(sigma / base)))
            h = (params["fault"], params["target"])
            common = min((chi2 for sev, _, chi2 in _best_on_segments(levels, x, base, phase, neutral, logged=logged)
                          if neutral is None or sev != neutral), default=math.inf)
            chi2_common[h] = min(chi2_common.get(h, math.inf), common)
            for sev, mu, chi2 in _best_on_segments(levels, x, sigma, phase, neutral, logged=logged):
                if neutral is not None and sev == neutral:
                    continue  # the no-fault end of a segment is the healthy hypothesis
                nll = 0.5 * chi2 + log_norm
                if h not in best or nll < best[h]["nll"]:
                    best[h] = {"fault": params["fault"], "kind": params["kind"], "target": params["target"],
                               "severity": sev, "level": _nearest_level(own, sev), "chi2": chi2, "nll": nll,
                               "load": {k: float(params[k]) for k in db.loads}}
                    mus[h] = mu
                    sigmas_of[h] = sigma
        if not reached:
            grid = sorted(set(db.table["speed_rpm"]))
            raise RecordingError(f"`spin.speed`: {speed:.6g} rpm is outside the database's speeds {grid[0]:g}-{grid[-1]:g} rpm "
                                 f"(+-{100 * SPEED_TOLERANCE:g}%)")
        n = len(space)
        for h, v in best.items():
            v["chi2_common"] = chi2_common[h]
        ranked, detection = _decide(list(best.values()), n)
        threshold = chi2_quantile(1.0 - OOD_ALPHA, n)
        top = ranked[0]
        healthy = next((h for h in ranked if h["kind"] == HEALTHY), top)
        grid = db.table["speed_rpm"].to_numpy()
        near = grid[np.argmin(np.abs(grid - speed))]
        refs = {"best": mus[(top["fault"], top["target"])], "healthy": mus[(healthy["fault"], healthy["target"])]}
        return Diagnosis(ranked, bool(top["chi2"] <= threshold), threshold, n, speed,
                         {f.column: float(v) for f, v in zip(space, x)}, {f.column: float(s) for f, s in zip(space, sigmas_of[(top["fault"], top["target"])])},
                         top, refs, X[grid == near], detection)

    def _mirrored(self, X: np.ndarray, cases: pd.DataFrame, params: dict, space: list[Feature], x: np.ndarray) -> np.ndarray:
        """The hypothesis's database cases with each one's static state on the recording's side.

        A fault of a kind in MIRRORED_KINDS leaves its axis without the force that centres it
        (`MIRRORED_KINDS`); with no load along that axis the machine is symmetric in it, and the
        rotor rests off centre on the + or the - side as its history has it: the database's cases
        at neighbouring speeds may lie on opposite sides, and their interpolation on neither. So
        a case whose target axis's mean Y_s has the other sign than the recording's is taken
        mirrored: the means and slopes of Y_s and I* of that axis direction at every bearing
        negated, and the two coils' mean currents of that axis direction swapped (the + coil of
        one side is the - coil of the other). X itself when the kind, the target or the load do
        not allow it."""
        kind, target = params["kind"], params["target"]
        if kind not in MIRRORED_KINDS or not target or target.rsplit(".", 1)[-1] not in ("y", "z"):
            return X
        ax = target.rsplit(".", 1)[-1]
        if any(float(params[k]) != 0.0 for k in self.db.loads if k.endswith(f"acceleration_{ax}")):
            return X
        pivot = next((j for j, f in enumerate(space) if f.column == f"{target}.Ys_mean_um"), None)
        if pivot is None or x[pivot] == 0.0:
            return X
        mine = [(j, f.column) for j, f in enumerate(space) if f.kind in ("mean", "slope") and f.column.split(".")[1:2] == [ax]]
        flip = [j for j, c in mine if ".Icoil_" not in c]
        index = {c: j for j, c in mine}
        swap = [(j, index[c.replace("_plus_", "_minus_")]) for j, c in mine
                if "Icoil_plus_" in c and c.replace("_plus_", "_minus_") in index]
        rows = cases.index.to_numpy()
        opposite = rows[np.sign(X[rows, pivot]) == -np.sign(x[pivot])]
        if opposite.size == 0:
            return X
        out = X.copy()
        out[np.ix_(opposite, flip)] *= -1.0
        for a, b in swap:
            out[opposite, a], out[opposite, b] = X[opposite, b], X[opposite, a]
        return out

    @staticmethod
    def _transient(kind: str, cases: pd.DataFrame, X: np.ndarray, slopes: np.ndarray) -> np.ndarray:
        """The slopes' tolerance of a hypothesis (`SLOPE_TRANSIENT`): 0 but for the slope features
        of a kind not in RAMP_KINDS, there SLOPE_TRANSIENT x the RMS of its cases' slopes."""
        out = np.zeros(X.shape[1])
        if kind in RAMP_KINDS or kind == HEALTHY or not slopes.any():
            return out
        out[slopes] = SLOPE_TRANSIENT * _column_rms(X[cases.index.to_numpy()][:, slopes])
        return out

    def _healthy_templates(self, X: np.ndarray, speed: float, phase: np.ndarray) -> dict[tuple, np.ndarray]:
        """The healthy template at the recording's speed per load level (the loads' values in
        `db.loads` order): the no-fault end of every fault kind's severity scale."""
        healthy = self.db.table[self.db.table["kind"] == HEALTHY]
        groups = healthy.groupby(self.db.loads, sort=False) if self.db.loads else [((), healthy)]
        out = {}
        for key, g in groups:
            mu = _interpolate(g["speed_rpm"].to_numpy(), X[g.index.to_numpy()], speed, phase)
            if mu is not None:
                out[key if isinstance(key, tuple) else (key,)] = mu
        return out

    def _healthy_scatter(self, X: np.ndarray, phase: np.ndarray) -> np.ndarray:
        """The RMS leave-one-out interpolation error over the healthy cases of every load level."""
        healthy = self.db.table[self.db.table["kind"] == HEALTHY]
        groups = healthy.groupby(self.db.loads, sort=False) if self.db.loads else [((), healthy)]
        return _loo_rms([g for _, g in groups], X, phase)


def glr_threshold(alpha: float, hypotheses: int) -> float:
    """The generalized likelihood ratio's threshold: the chi-square quantile with one degree of
    freedom (a fault hypothesis fits one severity more than the healthy one) at 1 - alpha /
    hypotheses, Bonferroni's bound for the best of that many."""
    z = NormalDist().inv_cdf(1.0 - alpha / (2.0 * max(1, hypotheses)))
    return z * z


def _decide(hypotheses: list[dict], n_features: int) -> tuple[list[dict], dict]:
    """Detect, then isolate. Detection tests the healthy hypothesis (at its best load) at the
    false-alarm level DETECTION_ALPHA, split between two tests: the omnibus one, its chi2 beyond
    the chi-square quantile 1 - alpha/2 for the number of features (the features do not fit a
    healthy machine, whatever the fault), and the generalized likelihood ratio, the healthy
    hypothesis's chi2 less the best fault hypothesis's, both under the healthy scatter alone
    (`chi2_common`: a pure test of a mean shift along a fault's direction, chi-square with one
    degree of freedom, the fitted severity, on a healthy machine), beyond
    `glr_threshold(alpha/2, the fault hypotheses)` (a fault of the database explains the features
    significantly better: a fault that moves a few features far, which the omnibus test over all
    of them dilutes). Not rejected, healthy is the
    verdict (score 1) and the fault hypotheses follow with score 0. Rejected, the fault
    hypotheses are ranked by their posterior among themselves (equal priors, L_h / sum L), the
    healthy one last with score 0. Every hypothesis keeps `isolation_score`, its posterior among
    the fault hypotheses (0 for healthy). Returns (the ranked hypotheses, the detection's numbers)."""
    healthy = [h for h in hypotheses if h["kind"] == HEALTHY]
    faults = sorted((h for h in hypotheses if h["kind"] != HEALTHY), key=lambda h: h["nll"])
    if faults:
        c = np.array([h["nll"] for h in faults])
        w = np.exp(-(c - c[0]))
        for h, p in zip(faults, w / w.sum()):
            h["isolation_score"] = float(p)
    omnibus = chi2_quantile(1.0 - DETECTION_ALPHA / 2, n_features)
    glr_limit = glr_threshold(DETECTION_ALPHA / 2, len(faults))
    glr = healthy[0]["chi2_common"] - min(h["chi2_common"] for h in faults) if healthy and faults else math.inf
    detected = not healthy or healthy[0]["chi2"] > omnibus or glr > glr_limit
    for h in healthy:
        h["isolation_score"] = 0.0
        h["score"] = 0.0 if detected else 1.0
    for h in faults:
        h["score"] = h["isolation_score"] if detected else 0.0
    ranked = faults + healthy if detected else healthy + faults
    info = {"detected": bool(detected), "healthy_chi2": float(healthy[0]["chi2"]) if healthy else math.nan,
            "threshold": float(omnibus), "glr": float(glr), "glr_threshold": float(glr_limit), "alpha": DETECTION_ALPHA}
    return ranked, info


def _loo_rms(frames: list[pd.DataFrame], X: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """The RMS over the frames (cases that differ only in speed) of the error of predicting each
    interior speed's features linearly from its two neighbours (zeros without three speeds)."""
    res = []
    for g in frames:
        g = g.sort_values("speed_rpm")
        s, idx = g["speed_rpm"].to_numpy(), g.index.to_numpy()
        for i in range(1, len(s) - 1):
            t = (s[i] - s[i - 1]) / (s[i + 1] - s[i - 1])
            a, b = X[idx[i - 1]], X[idx[i + 1]]
            d = b - a
            d[phase] = _wrap(d[phase])
            r = X[idx[i]] - (a + t * d)
            r[phase] = _wrap(r[phase])
            res.append(r)
    if not res:
        return np.zeros(X.shape[1])
    return _column_rms(np.asarray(res))


def _column_rms(v: np.ndarray) -> np.ndarray:
    """The RMS of each column of v over its finite entries (0 for a column without any)."""
    sq = np.square(v)
    n = np.sum(np.isfinite(sq), axis=0)
    return np.sqrt(np.where(n > 0, np.nansum(sq, axis=0) / np.maximum(n, 1), 0.0))


def _directions(f: Feature, source) -> np.ndarray | None:
    """The orbit directions (+1, -1) beside an ellipticity feature, from a table or a feature dict."""
    if f.kind != "ellipticity":
        return None
    col = f.column.replace("orbit_ellipticity", "orbit_direction")
    if isinstance(source, pd.DataFrame):
        return source[col].to_numpy(float) if col in source else None
    return np.array([float(source[col])]) if col in source else None


NEUTRAL_STEPS = 8
"""The points of a segment from the no-fault value at which chi2 is evaluated (`_from_neutral`)."""


def _best_on_segments(levels: list[tuple[float, np.ndarray]], x: np.ndarray, sigma: np.ndarray, phase: np.ndarray,
                      neutral: float | None = None, reach: float = NEUTRAL_REACH, logged: np.ndarray | None = None):
    """(severity, template, chi2) at every level and, between each two neighbouring levels that
    do not straddle the kind's `neutral` severity (no fault: a gain factor of 1; the healthy
    template is the level at it, so a segment may end there), at the minimum of chi2 along the
    straight line between their templates (a quadratic in the line's parameter t in [0, 1],
    minimised in closed form; beyond an outermost level, t up to EXTRAPOLATION further); the
    severity geometric in t between the two levels when both are positive, else linear. On a
    segment from the no-fault value, only the fraction `reach` of it next to the level, and,
    with `logged` (the features held as log10 of a value), along `_from_neutral`'s path (the
    straight line beyond the level)."""
    def chi2_of(mu):
        return float(np.sum((_residual(x, mu, phase) / sigma) ** 2))

    for i, (s, mu) in enumerate(levels):
        yield s, mu, chi2_of(mu)
        if i + 1 == len(levels):
            break
        s2, mu2 = levels[i + 1]
        if neutral is not None and (s - neutral) * (s2 - neutral) < 0:
            continue
        d = _residual(mu2, mu, phase)
        r0 = _residual(x, mu, phase)
        dd = float(np.sum((d / sigma) ** 2))
        if dd == 0:
            continue
        lo = -EXTRAPOLATION if _outermost(levels, i, neutral) else 0.0
        hi = 1.0 + EXTRAPOLATION if _outermost(levels, i + 1, neutral) else 1.0
        blended = logged is not None and neutral is not None and neutral in (s, s2)
        if blended:
            yield _from_neutral((s, mu), (s2, mu2), neutral, reach, logged, phase, chi2_of)
        if neutral is not None and s == neutral:
            lo = 1.0 if blended else 1.0 - reach  # blended: only the extrapolation beyond the level is left
        if neutral is not None and s2 == neutral:
            hi = 0.0 if blended else reach
        t = min(hi, max(lo, float(np.sum(r0 * d / sigma ** 2)) / dd))
        if t not in (0.0, 1.0):
            m = mu + t * d
            m[phase] = _wrap(m[phase])
            yield _severity_at(s, s2, t), m, chi2_of(m)


def _from_neutral(a: tuple[float, np.ndarray], b: tuple[float, np.ndarray], neutral: float, reach: float,
                  logged: np.ndarray, phase: np.ndarray, chi2_of) -> tuple[float, np.ndarray, float]:
    """The best (severity, template, chi2) of the segment between the healthy template (at the
    no-fault severity) and a level's, within the fraction `reach` next to the level, at
    NEUTRAL_STEPS points. A small fault adds its effect to the healthy machine's: the path blends
    the features' values, not their logarithms (for a log10 feature,
    log10((1 - w) 10^h + w 10^f), w the fault's share), so that a residual or a line that grows
    from nothing does not pass through every order of magnitude between the healthy floor and
    the level within the first percent of the severity."""
    (s_h, mu_h), (s_f, mu_f) = (a, b) if a[0] == neutral else (b, a)
    step = _residual(mu_f, mu_h, phase)
    both = logged & np.isfinite(mu_h) & np.isfinite(mu_f)
    values_h, values_f = 10.0 ** mu_h[both], 10.0 ** mu_f[both]
    best = None
    for w in np.linspace(1.0 - reach, 1.0, NEUTRAL_STEPS, endpoint=False):
        m = mu_h + w * step
        m[both] = np.log10((1.0 - w) * values_h + w * values_f)
        m[phase] = _wrap(m[phase])
        c = chi2_of(m)
        if best is None or c < best[2]:
            best = (_severity_at(s_h, s_f, w), m, c)
    return best


def _severity_at(s: float, s2: float, t: float) -> float:
    """The severity at the fraction t of the way from s to s2: geometric when both are positive,
    else linear."""
    return s * (s2 / s) ** t if s > 0 and s2 > 0 else s + t * (s2 - s)


def _outermost(levels: list, i: int, neutral: float | None) -> bool:
    """Whether level i is the last of its side: the first or the last level, not the no-fault one."""
    return i in (0, len(levels) - 1) and (neutral is None or levels[i][0] != neutral)


def _residual(x: np.ndarray, mu: np.ndarray, phase: np.ndarray) -> np.ndarray:
    """x - mu, phases wrapped to +-180 deg; 0 where the template has no value (a feature the
    hypothesis leaves undefined, such as the 1x response of a dead sensor's axis, which its
    other features already say: no 1x line)."""
    r = np.asarray(x, float) - mu
    r[phase] = _wrap(r[phase])
    return np.where(np.isfinite(r), r, 0.0)


def _nearest_level(levels: list[float], sev: float) -> float:
    return min(levels, key=lambda lv: abs(lv - sev))


def _wrap(deg: np.ndarray) -> np.ndarray:
    return (np.asarray(deg) + 180.0) % 360.0 - 180.0


def _interpolate(speeds: np.ndarray, rows: np.ndarray, s: float, phase: np.ndarray) -> np.ndarray | None:
    """The rows' value at speed s: linear between the two bracketing speeds (phases along the
    shorter arc), the nearest within SPEED_TOLERANCE outside; None beyond."""
    order = np.argsort(speeds)
    speeds, rows = speeds[order], rows[order]
    if s <= speeds[0] or s >= speeds[-1]:
        i = 0 if s <= speeds[0] else len(speeds) - 1
        return rows[i].copy() if abs(s - speeds[i]) <= SPEED_TOLERANCE * speeds[i] else None
    i = int(np.searchsorted(speeds, s)) - 1
    t = (s - speeds[i]) / (speeds[i + 1] - speeds[i])
    d = rows[i + 1] - rows[i]
    d[phase] = _wrap(d[phase])
    mu = rows[i] + t * d
    mu[phase] = _wrap(mu[phase])
    return mu


def diagnose_recording(rec: Recording, db: Database) -> tuple[Diagnosis, dict]:
    """Validates the recording against the database's machine, extracts its features and
    classifies them. Returns (the diagnosis, the features)."""
    from .scenarios.common import Machine

    machine = Machine(db.machine_file)
    layout = Layout.of(machine)
    validate(rec, layout)
    measured, window = feats.extract(rec.time, rec.channels, feats.nearest_retainers(machine), db.probes)
    return Classifier(db, layout, machine).diagnose(measured, window.revolutions), measured


def text_lines(d: Diagnosis, top: int = 5) -> list[str]:
    lines = [f"diagnosis at {d.speed_rpm:.1f} rpm over {d.n_features} features "
             f"(chi-square threshold {d.chi2_threshold:.1f} at alpha {OOD_ALPHA:g}):"]
    if d.detection:
        e = d.detection
        lines.append(f"  detection at alpha {e['alpha']:g}: healthy chi2 {e['healthy_chi2']:.1f} (limit {e['threshold']:.1f}), "
                     f"likelihood ratio of the best fault {e['glr']:.1f} (limit {e['glr_threshold']:.1f}): "
                     + ("fault detected" if e["detected"] else "no fault detected, healthy"))
    if not d.fits:
        c = d.closest
        lines.append(f"  no hypothesis fits: the closest, {_label(c)}, has chi2 {c['chi2']:.1f}")
        return lines
    lines.append(f"  {'#':>2s} {'fault':22s} {'target':10s} {'severity':>10s} {'score':>8s} {'chi2':>9s}")
    for i, h in enumerate(d.hypotheses[:top], 1):
        lines.append(f"  {i:2d} {h['fault']:22s} {h['target'] or '-':10s} {h['severity']:10.4g} {h['score']:8.4f} {h['chi2']:9.2f}")
    return lines


def _label(h: dict) -> str:
    target = f" {h['target']}" if h["target"] else ""
    sev = f" severity {h['severity']:g}" if h["kind"] != HEALTHY else ""
    return f"{h['fault']}{target}{sev}"
