"""Recordings of a running machine, the input of `scripts/diagnose` (docs/diagnosis.md has the format).

A recording is a table, CSV (`.csv`) or Parquet (`.parquet`), with a `time` column (s, uniformly
sampled, increasing) and one column per recorded channel, named as the FMU variable:
`<b>.<ax>.Ys` (sensor signal, m), `<b>.<ax>.Icc_plus` and `<b>.<ax>.Icc_minus` (coil current
commands, A), `spin.speed` (rad/s) or `spin.angle` (rad, a keyphasor), optionally
`<b>.<ax>.plus.current` and `<b>.<ax>.minus.current` (the coil currents the amplifiers measure,
A), `<retainer>.touchdowns` (a counter) or `<retainer>.contact` (0/1). Any subset of the axes may be
present; the spin speed (or angle) is needed. The recording is taken at a steady operating point:
the features are those of its last whole revolutions (`rotoramb.features`).

`validate` refuses what the features cannot be computed from, with an error naming the column:
no `time`, a value that is not finite, a non-uniform time, no spin speed, a speed that is not
steady, a sample rate too low for the 3x line, fewer than `features.MIN_REVOLUTIONS`
revolutions, a column that is not a channel of the machine (another machine's bearing, say).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from .features import HARMONICS, MIN_REVOLUTIONS, spin_angle

TIME = "time"
AXIS_CHANNELS = ("Ys", "Icc_plus", "Icc_minus", "plus.current", "minus.current")
SPIN_CHANNELS = ("spin.speed", "spin.angle")
RETAINER_CHANNELS = ("touchdowns", "contact")
STEADY_SPEED = 0.02
"""The largest relative spread (max - min) / mean of spin.speed a steady recording may have."""
UNIFORM_STEP = 1e-6
"""The largest relative deviation of a time step from the mean step."""


class RecordingError(ValueError):
    """The recording cannot be analysed; the message names the column."""


@dataclass(frozen=True)
class Recording:
    time: np.ndarray
    channels: dict[str, np.ndarray]
    source: str


@dataclass(frozen=True)
class Layout:
    """What a machine can record: its radial bearings and retainers."""

    machine: str
    bearings: tuple[str, ...]
    retainers: tuple[str, ...]

    def channels(self) -> list[str]:
        axes = [f"{b}.{ax}.{c}" for b in self.bearings for ax in ("y", "z") for c in AXIS_CHANNELS]
        return [*axes, *SPIN_CHANNELS, *(f"{r}.{c}" for r in self.retainers for c in RETAINER_CHANNELS)]

    @classmethod
    def of(cls, machine) -> "Layout":
        """The layout of a `rotoramb.scenarios.common.Machine`."""
        return cls(machine.name, tuple(b.name for b in machine.radial), tuple(machine.retainers))


def read_recording(path: str | os.PathLike) -> Recording:
    """Reads a CSV or Parquet recording (by the file's suffix) into float arrays."""
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        raise RecordingError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".csv":
        df = pd.read_csv(path)
    elif suffix in (".parquet", ".pq"):
        df = pd.read_parquet(path)
    else:
        raise RecordingError(f"{path}: a recording is .csv or .parquet, got {suffix!r}")
    cols = {}
    for c in df.columns:
        try:
            cols[str(c)] = df[c].to_numpy(dtype=float)
        except (TypeError, ValueError) as e:
            raise RecordingError(f"{path}: column {c!r} is not numeric ({e})") from None
    if TIME not in cols:
        raise RecordingError(f"{path}: no `{TIME}` column (s); the columns are {sorted(cols)}")
    t = cols.pop(TIME)
    return Recording(t, cols, str(path))


def write_recording(path: str | os.PathLike, time: np.ndarray, channels: Mapping[str, np.ndarray]) -> Path:
    """Writes a recording as Parquet or CSV (by the suffix; CSV floats round-trip exactly)."""
    import pandas as pd

    path = Path(path)
    df = pd.DataFrame({TIME: np.asarray(time, float), **{k: np.asarray(v, float) for k, v in channels.items()}})
    if path.suffix.lower() == ".csv":
        df.to_csv(path, index=False, float_format="%.17g")
    else:
        df.to_parquet(path, index=False)
    return path


def validate(rec: Recording, layout: Layout) -> float:
    """Checks the recording against the machine's layout; returns its mean speed (rad/s)."""
    where = rec.source
    _finite(where, TIME, rec.time)
    for name, x in rec.channels.items():
        _finite(where, name, x)
    _known_channels(where, rec.channels, layout)
    if len(rec.time) < 3:
        raise RecordingError(f"{where}: `{TIME}` has {len(rec.time)} samples")
    dt = np.diff(rec.time)
    h = float(np.mean(dt))
    if not h > 0 or np.max(np.abs(dt - h)) > UNIFORM_STEP * h:
        raise RecordingError(f"{where}: `{TIME}` must increase in uniform steps (steps from {dt.min():.6g} to {dt.max():.6g} s)")
    omega, spin_col = _speed(where, rec)
    f_rot = omega / (2 * math.pi)
    fs = 1.0 / h
    top = max(HARMONICS)
    if fs <= 2 * top * f_rot:
        raise RecordingError(f"{where}: `{TIME}`: the sample rate {fs:.6g} Hz is too low for the {top}x line at "
                             f"{omega * 30 / math.pi:.6g} rpm ({top * f_rot:.6g} Hz); it must exceed {2 * top * f_rot:.6g} Hz")
    revs = (len(rec.time)) * h * f_rot
    if revs < MIN_REVOLUTIONS:
        raise RecordingError(f"{where}: `{TIME}`: the recording spans {revs:.3g} revolutions ({len(rec.time) * h:.6g} s at "
                             f"{omega * 30 / math.pi:.6g} rpm from `{spin_col}`); the 1x line and the sub-synchronous band "
                             f"need at least {MIN_REVOLUTIONS} ({MIN_REVOLUTIONS / f_rot:.6g} s)")
    return omega


def _finite(where: str, name: str, x: np.ndarray) -> None:
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        raise RecordingError(f"{where}: column `{name}` has {bad.size} values that are not finite (NaN or inf), "
                             f"the first in data row {int(bad[0]) + 1}")


def _known_channels(where: str, channels: Mapping[str, np.ndarray], layout: Layout) -> None:
    known = set(layout.channels())
    for name in channels:
        if name not in known:
            raise RecordingError(
                f"{where}: column `{name}` is not a channel of machine {layout.machine!r} (radial bearings "
                f"{', '.join(layout.bearings)}; channels <bearing>.<y|z>.{{{','.join(AXIS_CHANNELS)}}}, "
                f"{', '.join(SPIN_CHANNELS)}, <retainer>.{{{','.join(RETAINER_CHANNELS)}}})")
    for b in layout.bearings:
        for ax in ("y", "z"):
            plus, minus = f"{b}.{ax}.Icc_plus", f"{b}.{ax}.Icc_minus"
            if (plus in channels) != (minus in channels):
                missing = minus if plus in channels else plus
                raise RecordingError(f"{where}: column `{missing}` is missing: I* needs both coil current commands")
    if not any(f"{b}.{ax}.{c}" in channels for b in layout.bearings for ax in ("y", "z") for c in ("Ys", "Icc_plus")):
        raise RecordingError(f"{where}: no `<bearing>.<y|z>.Ys` or `Icc_plus`/`Icc_minus` column of machine "
                             f"{layout.machine!r} (bearings {', '.join(layout.bearings)})")


def _speed(where: str, rec: Recording) -> tuple[float, str]:
    if "spin.speed" in rec.channels:
        w = rec.channels["spin.speed"]
        col = "spin.speed"
        phi = spin_angle(rec.time, w)
        spread = (float(np.max(w)) - float(np.min(w))) / abs(float(np.mean(w))) if np.mean(w) != 0 else math.inf
    elif "spin.angle" in rec.channels:
        phi = rec.channels["spin.angle"]
        col = "spin.angle"
        rate = np.diff(phi) / np.diff(rec.time)
        spread = (float(np.max(rate)) - float(np.min(rate))) / abs(float(np.mean(rate))) if np.mean(rate) != 0 else math.inf
    else:
        raise RecordingError(f"{where}: no `spin.speed` column (rad/s) (or `spin.angle`, rad): the features need the rotation")
    omega = float((phi[-1] - phi[0]) / (rec.time[-1] - rec.time[0]))
    if not omega > 0:
        raise RecordingError(f"{where}: `{col}`: the mean speed is {omega:.6g} rad/s; the features need a positive speed")
    if spread > STEADY_SPEED:
        raise RecordingError(f"{where}: `{col}`: the speed varies by {100 * spread:.3g}% over the recording; a recording is "
                             f"taken at a steady speed (at most {100 * STEADY_SPEED:g}%)")
    return omega, col


def recorded_channels(machine, retainers: bool = True) -> list[str]:
    """The channels the campaign records for a machine's recordings."""
    layout = Layout.of(machine)
    axes = [f"{b}.{ax}.{c}" for b in layout.bearings for ax in ("y", "z") for c in AXIS_CHANNELS]
    return [*axes, "spin.speed", *([f"{r}.{c}" for r in layout.retainers for c in RETAINER_CHANNELS] if retainers else [])]

