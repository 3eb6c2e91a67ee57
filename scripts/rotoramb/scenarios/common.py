"""What the scenarios share: reading a machine file (SI values, the magnet constants and a
rigid-body view of the rotor), writing a modified machine file, exporting its FMUs, the output
folder (PNG, CSV, summary.json) and a progress line."""

from __future__ import annotations

import csv
import json
import math
import os
import re
import sys
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from .. import fmus

# --- units (docs/machine-file.md) -------------------------------------------------------------
_UNITS = {
    "m": 1.0, "mm": 1e-3, "cm": 1e-2, "um": 1e-6, "µm": 1e-6, "km": 1e3,
    "kg": 1.0, "g": 1e-3, "t": 1e3,
    "kg/m^3": 1.0, "g/cm^3": 1e3,
    "Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9, "N/m^2": 1.0, "N/mm^2": 1e6, "MN/m^2": 1e6,
    "N/m": 1.0, "N/mm": 1e3, "kN/mm": 1e6, "MN/m": 1e6, "N/um": 1e6,
    "Nm/rad": 1.0, "Nm": 1.0, "kNm/rad": 1e3, "MNm/rad": 1e6, "kNm": 1e3,
    "Ns/m": 1.0, "kNs/m": 1e3, "N": 1.0, "kN": 1e3, "MN": 1e6,
    "kgm^2": 1.0, "gcm^2": 1e-7, "kgmm^2": 1e-6,
    "s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "ns": 1e-9,
    "rad": 1.0, "deg": math.pi / 180.0, "rad/s": 1.0, "rpm": math.pi / 30.0,
    "m/s^2": 1.0, "A": 1.0, "mA": 1e-3, "V": 1.0, "kV": 1e3, "mV": 1e-3,
    "Ohm": 1.0, "Ω": 1.0, "mOhm": 1e-3, "kOhm": 1e3, "H": 1.0, "mH": 1e-3, "uH": 1e-6, "µH": 1e-6,
    "Hz": 1.0, "kHz": 1e3, "MHz": 1e6, "kg/m": 1.0,
}


def quantity(v: Any, default: float | None = None) -> float:
    """A machine-file quantity in SI: 0.3 -> 0.3, "20 mH" -> 0.02, "3600 rpm" -> rad/s.
    ("Hz" reads as cycles per second: callers that mean an angular speed convert.)"""
    if v is None:
        if default is None:
            raise ValueError("missing quantity")
        return default
    if isinstance(v, (int, float)):
        return float(v)
    m = re.fullmatch(r"\s*([-+]?[0-9.]+(?:[eE][-+]?[0-9]+)?)\s*(.*?)\s*", str(v))
    if not m:
        raise ValueError(f"not a quantity: {v!r}")
    unit = m.group(2).replace(" ", "").replace("*", "").replace("·", "").replace("²", "^2").replace("³", "^3")
    if unit == "g" or unit not in _UNITS:
        if unit == "g":  # acceleration in g or a mass in grams: only gravity uses it as an acceleration
            return float(m.group(1)) * 1e-3
        raise ValueError(f"unknown unit in {v!r}")
    return float(m.group(1)) * _UNITS[unit]


@dataclass(frozen=True)
class Magnet:
    G_m: float
    L0: float
    S: float
    S0: float
    R: float
    I0: float
    Imax: float

    @property
    def C(self) -> float:
        """G_m L0 S0 / 2 (H m): F = C (I / (S0 - Y))^2 for one magnet."""
        return self.G_m * self.L0 * self.S0 / 2.0

    @property
    def ks(self) -> float:
        """Negative stiffness of the opposed pair at the bias, 4 C I0^2 / S0^3 (N/m)."""
        return 4.0 * self.C * self.I0 ** 2 / self.S0 ** 3

    @property
    def ki(self) -> float:
        """Current gain of the pair, 4 C I0 / S0^2 (N/A)."""
        return 4.0 * self.C * self.I0 / self.S0 ** 2


def magnet(table: Mapping) -> Magnet:
    return Magnet(G_m=quantity(table.get("G_m", 1.0)), L0=quantity(table["L0"]), S=quantity(table["S"]),
                  S0=quantity(table["S0"]), R=quantity(table["R"]), I0=quantity(table["I0"]), Imax=quantity(table["Imax"]))


@dataclass(frozen=True)
class RadialBearing:
    name: str
    position: float
    support_stiffness: float
    magnet: Magnet
    sensor_position: float
    T1: float
    t0: float
    amplifier: Mapping | None


@dataclass(frozen=True)
class AxialBearing:
    name: str
    magnet: Magnet
    lower_stop: float
    """Travel from the centre down to the lower stop (m)."""
    upper_stop: float
    stop_stiffness: float

    def magnet_force(self, x: np.ndarray, i_plus: np.ndarray, i_minus: np.ndarray) -> np.ndarray:
        """The magnets' net force on the rotor, up (N): the upper ("+") magnet pulls with
        C (I+ / (S0 - x))^2, the lower with C (I- / (S0 + x))^2 (section D, x up)."""
        m = self.magnet
        return m.C * ((np.asarray(i_plus) / (m.S0 - x)) ** 2 - (np.asarray(i_minus) / (m.S0 + x)) ** 2)


class Machine:
    """The machine file, parsed (`raw`) and in SI where the scenarios need it."""

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path).resolve()
        with open(self.path, "rb") as f:
            self.raw: dict = tomllib.load(f)
        self.name: str = self.raw["name"]
        ctl = self.raw.get("controller", {})
        self.T2 = quantity(ctl.get("T2"))
        self.A_pr = float(ctl.get("A_pr", 0.0))
        self.B_dif = float(ctl.get("B_dif", 0.0))
        self.C_int = float(ctl.get("C_int", 0.0))
        sensors = {s.get("bearing"): s for s in self.raw.get("sensor", [])}
        self.radial: list[RadialBearing] = []
        for b in self.raw.get("radial_amb", []):
            s = sensors.get(b["name"], {})
            self.radial.append(RadialBearing(
                name=b["name"], position=quantity(b["position"]), support_stiffness=quantity(b["support_stiffness"]),
                magnet=magnet(b["magnet"]), sensor_position=quantity(s.get("position", b["position"])),
                T1=quantity(s.get("T1", 0.0)), t0=quantity(b.get("sampling_offset", 0.0)), amplifier=b.get("amplifier")))
        self.axial_names = [a["name"] for a in self.raw.get("axial_amb", [])]
        self.axial: list[AxialBearing] = [
            AxialBearing(name=a["name"], magnet=magnet(a["magnet"]), lower_stop=quantity(a["lower_stop_clearance"]),
                         upper_stop=quantity(a["upper_stop_clearance"]), stop_stiffness=quantity(a["stop_stiffness"]))
            for a in self.raw.get("axial_amb", [])]
        self.vertical = self.raw.get("orientation", "horizontal") == "vertical"
        self.gravity = quantity(self.raw.get("gravity", 9.80665))
        self.retainers = [r["name"] for r in self.raw.get("retainer", [])]
        self.retainer_clearance = {r["name"]: quantity(r["bore_radius"]) - quantity(r["rotor_radius"])
                                   for r in self.raw.get("retainer", [])}
        sp = self.raw.get("spin", {})
        self.rated_speed = quantity(sp.get("rated_speed", 0.0))  # rad/s

    def bearing(self, name: str) -> RadialBearing:
        return next(b for b in self.radial if b.name == name)

    # --- rigid body from the geometry (sections as cylinders, disks) ---------------------------
    def mass_elements(self) -> list[tuple[float, float, float]]:
        """(mass, axial centre, diametral inertia about its own centre) of each section and disk."""
        mats = self.raw.get("materials", {})
        out, x = [], 0.0
        for s in self.raw["section"]:
            L, D, d = quantity(s["length"]), quantity(s["outer_diameter"]), quantity(s.get("inner_diameter", 0.0))
            m = quantity(mats[s["material"]]["rho"]) * math.pi / 4 * (D * D - d * d) * L
            Id = m * (3 * (D * D + d * d) / 4 + L * L) / 12
            ma = quantity(s.get("added_mass_per_length", 0.0)) * L
            out.append((m + ma, x + L / 2, Id + ma * (3 * D * D / 4 + L * L) / 12))
            x += L
        for disk in self.raw.get("disk", []):
            pos = quantity(disk["position"])
            if "geometry" in disk:
                g = disk["geometry"]
                D, d, t = quantity(g["outer_diameter"]), quantity(g.get("inner_diameter", 0.0)), quantity(g["thickness"])
                m = quantity(mats[g["material"]]["rho"]) * math.pi / 4 * (D * D - d * d) * t
                Id = m * (3 * (D * D + d * d) / 4 + t * t) / 12
            else:
                m, Id = quantity(disk["mass"]), quantity(disk.get("diametral_inertia", 0.0))
            out.append((m, pos, Id))
        return out

    @property
    def length(self) -> float:
        return sum(quantity(s["length"]) for s in self.raw["section"])

    @property
    def mass(self) -> float:
        return sum(m for m, _, _ in self.mass_elements())

    @property
    def mass_centre(self) -> float:
        return sum(m * x for m, x, _ in self.mass_elements()) / self.mass

    @property
    def diametral_inertia(self) -> float:
        xc = self.mass_centre
        return sum(Id + m * (x - xc) ** 2 for m, x, Id in self.mass_elements())

    def static_share(self) -> dict[str, float]:
        """The rotor mass carried by each of two radial bearings of a (rigid) rotor by the lever
        rule: m_i = m |x_j - x_c| / |x_j - x_i|."""
        if len(self.radial) != 2:
            raise ValueError("the static share is defined here for two radial bearings")
        a, b = self.radial
        xc, m = self.mass_centre, self.mass
        return {a.name: m * (b.position - xc) / (b.position - a.position),
                b.name: m * (xc - a.position) / (b.position - a.position)}

    def bearing_modal_masses(self) -> tuple[float, float]:
        """The two effective masses of a rigid rotor seen at two bearings: 1 / the eigenvalues of
        B M^-1 B^T (B maps translation and tilt about the mass centre to the bearing
        displacements). With identical collocated bearings the rigid rotor's closed loop splits
        exactly into these two single-mass loops."""
        a, b = self.radial[:2]
        xc = self.mass_centre
        B = np.array([[1.0, a.position - xc], [1.0, b.position - xc]])
        Minv = np.diag([1.0 / self.mass, 1.0 / self.diametral_inertia])
        ev = np.linalg.eigvalsh(B @ Minv @ B.T)
        return tuple(sorted(1.0 / ev))  # type: ignore[return-value]


# --- writing a machine file ---------------------------------------------------------------------
def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {v!r} to TOML")


def dumps_toml(data: Mapping) -> str:
    """A small TOML writer for machine files: top-level keys, tables (one level, e.g.
    [materials.steel] from nested dicts), arrays of tables; inner dicts inline."""
    lines: list[str] = []
    tables, arrays = [], []
    for k, v in data.items():
        if isinstance(v, Mapping):
            tables.append((k, v))
        elif isinstance(v, list) and v and all(isinstance(x, Mapping) for x in v):
            arrays.append((k, v))
        else:
            lines.append(f"{k} = {_toml_value(v)}")

    def table(prefix: str, t: Mapping) -> None:
        if t and all(isinstance(x, Mapping) for x in t.values()):  # e.g. [materials.steel]
            for k, v in t.items():
                table(f"{prefix}.{k}", v)
            return
        lines.append("")
        lines.append(f"[{prefix}]")
        for k, v in t.items():
            lines.append(f"{k} = {_toml_value(v)}")

    for k, v in tables:
        table(k, v)
    for k, items in arrays:
        for item in items:
            lines.append("")
            lines.append(f"[[{k}]]")
            for kk, vv in item.items():
                lines.append(f"{kk} = {_toml_value(vv)}")
    return "\n".join(lines) + "\n"


def write_machine(raw: Mapping, path: str | os.PathLike) -> Path:
    """Writes a machine file (only when its text changes, so that the FMU export cache holds)."""
    path = Path(path)
    text = dumps_toml(raw)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text() != text:
        path.write_text(text)
    return path


# --- the output folder ----------------------------------------------------------------------------
class Progress:
    """A one-line percentage on stderr (only when it is a terminal or `force`), e.g.
    `runup: 42%`; `done()` ends the line."""

    def __init__(self, label: str, enabled: bool = True):
        self.label = label
        self.enabled = enabled
        self.last = -1
        self.t0 = time.monotonic()

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        pct = int(100 * min(max(fraction, 0.0), 1.0))
        if pct != self.last:
            self.last = pct
            end = "\r" if sys.stderr.isatty() else "\n"
            if sys.stderr.isatty() or pct % 25 == 0:
                print(f"  {self.label}: {pct:3d}%  ({time.monotonic() - self.t0:.0f} s)", end=end, file=sys.stderr, flush=True)

    def done(self) -> None:
        if self.enabled and sys.stderr.isatty():
            print(file=sys.stderr)


def write_csv(path: str | os.PathLike, header: Sequence[str], rows: Iterable[Sequence]) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in rows:
            w.writerow([f"{x:.9g}" if isinstance(x, float) else x for x in r])
    return path


def _jsonable(v: Any) -> Any:
    if isinstance(v, Mapping):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if math.isfinite(f) else None
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, Path):
        return str(v)
    return v


def write_summary(out: Path, summary: Mapping) -> Path:
    p = Path(out) / "summary.json"
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(_jsonable(summary), indent=2) + "\n")
    return p


@dataclass
class Context:
    """What a scenario gets from the CLI (or a test)."""

    machine: Path
    out: Path
    quick: bool = False
    progress: bool = True
    fmu_dir: Path | None = None
    """Where to export the FMUs (default target/fmus/<name>/)."""

    def export(self, machine: str | os.PathLike | None = None) -> fmus.MachineFmus:
        m = Path(machine) if machine is not None else self.machine
        out = None
        if self.fmu_dir is not None:
            out = self.fmu_dir / fmus.machine_name(m)
        return fmus.export_fmus(m, out)

    def bar(self, label: str) -> Progress:
        return Progress(label, self.progress)


def rpm(omega: float | np.ndarray) -> float | np.ndarray:
    return np.asarray(omega) * 30.0 / math.pi if isinstance(omega, np.ndarray) else omega * 30.0 / math.pi
