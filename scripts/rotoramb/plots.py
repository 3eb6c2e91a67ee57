"""Figures with matplotlib's Agg backend (no display needed)."""

from __future__ import annotations

import csv
import os
from collections import defaultdict
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_campbell(campbell_csv: str | os.PathLike) -> dict[tuple[int, str], tuple[np.ndarray, np.ndarray]]:
    """campbell.csv (speed_rpm,mode,whirl,frequency_hz) as {(mode, whirl): (rpm, hz)}, sorted by speed."""
    branches: dict[tuple[int, str], list[tuple[float, float]]] = defaultdict(list)
    with open(campbell_csv, newline="") as f:
        for row in csv.DictReader(f):
            branches[(int(row["mode"]), row["whirl"])].append((float(row["speed_rpm"]), float(row["frequency_hz"])))
    out = {}
    for key, pts in branches.items():
        pts.sort()
        a = np.array(pts)
        out[key] = (a[:, 0], a[:, 1])
    return out


def read_critical(critical_csv: str | os.PathLike) -> list[dict]:
    """critical_speeds.csv (speed_rpm,frequency_hz,mode,whirl) as a list of dicts."""
    with open(critical_csv, newline="") as f:
        return [
            {"speed_rpm": float(r["speed_rpm"]), "frequency_hz": float(r["frequency_hz"]), "mode": int(r["mode"]), "whirl": r["whirl"]}
            for r in csv.DictReader(f)
        ]


def save(fig, png) -> Path:
    """Lays the figure out, writes it to `png` (making its folder) and closes it."""
    png = Path(png)
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png)
    plt.close(fig)
    return png


def plot_campbell(campbell_csv, critical_csv, png, title: str | None = None, max_modes: int | None = None) -> Path:
    """The Campbell diagram: whirl frequency against speed for every mode (forward solid,
    backward dashed), the 1x line, and the critical speeds marked where they cross it."""
    branches = read_campbell(campbell_csv)
    critical = read_critical(critical_csv)
    fig, ax = plt.subplots(figsize=(10, 7), dpi=120)
    top_rpm = max(rpm.max() for rpm, _ in branches.values())
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fmax = max(float(np.max(hz)) for _, hz in branches.values())
    ytop = min(fmax, max(top_rpm / 60.0 * 3.0, 1.0)) * 1.05
    for (mode, whirl), (rpm, hz) in sorted(branches.items()):
        if max_modes is not None and mode > max_modes:
            continue
        visible = float(np.min(hz)) < ytop
        c = colors[(mode - 1) % len(colors)]
        ax.plot(rpm, hz, ls="-" if whirl == "forward" else "--", color=c, lw=1.4,
                label=f"mode {mode}" if whirl == "forward" and visible else None)
    x = np.array([0.0, top_rpm])
    ax.plot(x, x / 60.0, color="k", lw=1.2, label="1x (spin)")
    for i, c in enumerate(sorted(critical, key=lambda c: c["speed_rpm"])):
        ax.plot(c["speed_rpm"], c["frequency_hz"], "o", color="red", ms=7, mfc="none", mew=1.8)
        # Alternate the labels below-right and above-left, so that close pairs stay readable.
        dx, dy, ha = (8, -26, "left") if i % 2 == 0 else (-8, 14, "right")
        ax.annotate(f'{c["speed_rpm"]:.0f} rpm, mode {c["mode"]} {c["whirl"]}', (c["speed_rpm"], c["frequency_hz"]),
                    textcoords="offset points", xytext=(dx, dy), ha=ha, fontsize=8, color="red")
    if critical:
        ax.plot([], [], "o", color="red", mfc="none", mew=1.8, label="critical speed")
    ax.set_xlim(0, top_rpm)
    ax.set_ylim(0, ytop)
    ax.set_xlabel("spin speed (rpm)")
    ax.set_ylabel("whirl frequency (Hz)")
    ax.set_title(title or "Campbell diagram (solid: forward whirl, dashed: backward)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize=8, ncol=2)
    return save(fig, png)


def plot_signals(time: np.ndarray, signals: Mapping[str, np.ndarray], png, ylabel: str = "", scale: float = 1.0,
                 title: str | None = None, hlines: Sequence[float] = ()) -> Path:
    """Time series, one line per signal (values multiplied by `scale`), with optional
    horizontal lines (e.g. the retainer clearance)."""
    fig, ax = plt.subplots(figsize=(10, 5), dpi=110)
    for name, y in signals.items():
        ax.plot(time, np.asarray(y) * scale, lw=1.0, label=name)
    for h in hlines:
        ax.axhline(h, color="k", ls=":", lw=1)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return save(fig, png)


def plot_orbit(y: np.ndarray, z: np.ndarray, png, scale: float = 1e6, clearance: float | None = None,
               title: str | None = None) -> Path:
    """An orbit (z against y, in um by default), with the retainer clearance circle."""
    fig, ax = plt.subplots(figsize=(6, 6), dpi=110)
    ax.plot(np.asarray(y) * scale, np.asarray(z) * scale, lw=0.8)
    if clearance is not None:
        th = np.linspace(0, 2 * np.pi, 361)
        ax.plot(clearance * scale * np.cos(th), clearance * scale * np.sin(th), "k:", lw=1)
    ax.set_aspect("equal")
    ax.set_xlabel("y (um)" if scale == 1e6 else "y")
    ax.set_ylabel("z (um)" if scale == 1e6 else "z")
    if title:
        ax.set_title(title)
    ax.grid(True, alpha=0.3)
    return save(fig, png)
