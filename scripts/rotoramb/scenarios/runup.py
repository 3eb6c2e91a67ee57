"""`runup`: the rotor is accelerated from 0 to 3600 rpm with the prescribed-speed mode
(`spin.prescribed` = true; the input `drive.speed` is set every communication step to the ramp's
value at the step's end, and the rotor FMU ramps linearly over the step), the displacement at the
upper radial AMB is recorded, and its largest amplitude per speed bin is plotted against speed
(the paper's Figure 5) with the critical speeds marked.

Critical speeds, two ways (both from `fmu-export modes`, forward whirl, the imbalance's):
- "basis": the machine file as it is (support stiffness c_n as written);
- "effective": with each bearing's c_n replaced by the effective stiffness of its sampled PD
  loop at the whirl frequency, k_eff(w) = Re[ki (A_pr + B_dif (1 - e^{-iwT2})/T2) e^{-iwT2}
  e^{-iwT2/2} sinc(wT2/2) / (1 + iwT1)] - ks (rigid.dynamic_stiffness; one sample of delay, the
  zero-order hold, the sensor lag; the current loop taken as ideal). A critical speed is where the
  forward whirl crosses 1x, so w = the spin speed there: the machine is rewritten with
  c_n = k_eff(w) and re-analysed until the critical speed moves by less than 0.05 rpm (a fixed
  point, 3 to 5 passes). The loop's damping (Im / w) is reported too: it is what shifts the peak
  of the response above the critical speed (for a single mode with damping ratio zeta the
  imbalance response peaks at 1 / sqrt(1 - 2 zeta^2) times the critical speed).

Outputs: runup.png (max amplitude per speed bin, critical speeds marked), runup_time.png
(displacement and speed against time), runup.csv (speed bin, max amplitude), critical_speeds.csv
(basis and effective), summary.json.
"""

from __future__ import annotations

import copy
import csv
import math
from pathlib import Path

import numpy as np

from .. import fmus
from ..cosim import cosimulate
from ..plots import read_critical, save
from .common import Context, Machine, write_csv, write_machine, write_summary
from .rigid import dynamic_stiffness


def averaged_bandwidth(rotor_fmu: Path, parameters: dict) -> float:
    """The averaged amplifier's current-loop bandwidth (rad/s) the run used: the parameter if it
    was set, else the rotor FMU's start value."""
    if "amplifier.bandwidth" in parameters:
        return float(parameters["amplifier.bandwidth"])
    from fmpy import read_model_description
    md = read_model_description(str(rotor_fmu))
    return float(next(v.start for v in md.modelVariables if v.name == "amplifier.bandwidth"))


def bearing_dynamic_stiffness(machine: Machine, omega: float, A_pr: float | None = None, B_dif: float | None = None,
                              amplifier_bandwidth: float | None = None) -> dict[str, complex]:
    """-F/Y of each radial bearing's PD loop at the frequency omega (rad/s)."""
    A = machine.A_pr if A_pr is None else A_pr
    B = machine.B_dif if B_dif is None else B_dif
    return {b.name: complex(dynamic_stiffness(omega, A, B, b.magnet.ks, b.magnet.ki, b.T1, machine.T2, amplifier_bandwidth))
            for b in machine.radial}


def _forward(crit: list[dict]) -> list[dict]:
    return sorted((c for c in crit if c["whirl"] == "forward"), key=lambda c: c["speed_rpm"])


def critical_speeds(machine: Machine, work: Path, max_rpm: float, A_pr: float | None = None, B_dif: float | None = None,
                    amplifier_bandwidth: float | None = None) -> dict:
    """Forward critical speeds below 1.5 max_rpm: 'basis' (c_n of the file) and 'effective' (c_n =
    k_eff at each critical's own frequency, iterated to a fixed point)."""
    speeds = f"0:{1.5 * max_rpm:.6g}:301"
    rep = fmus.export_modes(machine.path, work / "basis", speeds=speeds)
    basis = _forward(read_critical(rep.critical))
    effective = []
    for c in basis:
        n = c["speed_rpm"]
        for it in range(12):
            w = n * math.pi / 30
            ks = bearing_dynamic_stiffness(machine, w, A_pr, B_dif, amplifier_bandwidth)
            raw = copy.deepcopy(machine.raw)
            for b in raw["radial_amb"]:
                b["support_stiffness"] = max(ks[b["name"]].real, 1.0)
            path = write_machine(raw, work / f"mode{c['mode']}" / "machine.toml")
            crit = _forward(read_critical(fmus.export_modes(path, path.parent, speeds=speeds).critical))
            same = [x for x in crit if x["mode"] == c["mode"]]
            if not same:
                n = math.nan
                break
            n_new = same[0]["speed_rpm"]
            done = abs(n_new - n) < 0.05
            n = n_new
            if done:
                break
        w = n * math.pi / 30
        ks = bearing_dynamic_stiffness(machine, w, A_pr, B_dif, amplifier_bandwidth) if math.isfinite(n) else {}
        effective.append({"mode": c["mode"], "speed_rpm": n, "frequency_hz": n / 60,
                          "k_eff_N_per_m": {k: v.real for k, v in ks.items()},
                          "d_eff_N_s_per_m": {k: v.imag / w for k, v in ks.items()} if ks else {}})
    return {"basis": [{"mode": c["mode"], "speed_rpm": c["speed_rpm"], "frequency_hz": c["frequency_hz"]} for c in basis],
            "effective": effective}


def amplitude_per_bin(speed_rpm: np.ndarray, amp: np.ndarray, bin_rpm: float, lo: float, hi: float):
    edges = np.arange(lo, hi + bin_rpm * 0.5, bin_rpm)
    idx = np.digitize(speed_rpm, edges) - 1
    centres, amax = [], []
    for k in range(len(edges) - 1):
        sel = idx == k
        if sel.any():
            centres.append(0.5 * (edges[k] + edges[k + 1]))
            amax.append(float(np.max(amp[sel])))
    return np.array(centres), np.array(amax)


def synchronous_per_bin(speed_rpm, angle, y, z, bin_rpm: float, lo: float, hi: float):
    """The forward 1x whirl radius per speed bin, |mean((y + i z) e^{-i phi})| over the bin's
    samples (phi the spin angle): the imbalance response, without the switching noise and the
    non-synchronous motion that A_max also contains."""
    edges = np.arange(lo, hi + bin_rpm * 0.5, bin_rpm)
    idx = np.digitize(speed_rpm, edges) - 1
    w = (np.asarray(y) + 1j * np.asarray(z)) * np.exp(-1j * np.asarray(angle))
    centres, amp = [], []
    for k in range(len(edges) - 1):
        sel = idx == k
        # At least one revolution in the bin, so that the mean rejects the other frequencies.
        if sel.sum() > 1 and np.ptp(np.asarray(angle)[sel]) >= 2 * np.pi:
            centres.append(0.5 * (edges[k] + edges[k + 1]))
            amp.append(float(np.abs(np.mean(w[sel]))))
    return np.array(centres), np.array(amp)


def run(ctx: Context, start_rpm: float = 0.0, end_rpm: float = 3600.0, ramp_time: float | None = None,
        B_dif: float | None = None, A_pr: float | None = None, amplifier: str = "switching", bearing: str | None = None,
        bin_rpm: float | None = None, imbalance_scale: float = 1.0) -> dict:
    machine = Machine(ctx.machine)
    fm = ctx.export()
    T = ramp_time or (5.0 if ctx.quick else 20.0)
    b_name = bearing or machine.radial[-1].name  # the upper one (x up)
    h = machine.T2
    w0, w1 = start_rpm * math.pi / 30, end_rpm * math.pi / 30
    params: dict = {"spin.prescribed": True, "spin.initial_speed": w0, "drive.speed": w0,
                    "amplifier.averaged": amplifier == "averaged", "imbalance.scale": imbalance_scale}
    for b in machine.radial:
        for ax in ("y", "z"):
            if A_pr is not None:
                params[f"{b.name}.{ax}.A_pr"] = A_pr
            if B_dif is not None:
                params[f"{b.name}.{ax}.B_dif"] = B_dif

    def inputs(t0, t1):
        return {"drive.speed": w0 + (w1 - w0) * min(t1 / T, 1.0)}

    record = ["spin.speed", "spin.angle"] + [f"{bb.name}.{ax}.displacement" for bb in machine.radial for ax in ("y", "z")] \
        + [f"{r}.touchdowns" for r in machine.retainers]
    bar = ctx.bar("runup")
    res = cosimulate([fm.rotor, fm.amb], stop_time=T, step_size=h, record=record, parameters=params, inputs=inputs,
                     progress=bar)
    bar.done()
    t = res.time
    n = res["spin.speed"] * 30 / math.pi
    y, z = res[f"{b_name}.y.displacement"], res[f"{b_name}.z.displacement"]
    amp = np.hypot(y, z)
    bin_rpm = bin_rpm or (25.0 if end_rpm - start_rpm > 1000 else 10.0)
    centres, amax = amplitude_per_bin(n, amp, bin_rpm, start_rpm, end_rpm)
    k = int(np.argmax(amax))
    peak_amp, peak_rpm = float(amax[k]), float(centres[k])
    c1, a1 = synchronous_per_bin(n, res["spin.angle"], y, z, bin_rpm, start_rpm, end_rpm)
    k1 = int(np.argmax(a1)) if a1.size else 0

    crit = critical_speeds(machine, ctx.out / "modes", max(end_rpm, 1.0), A_pr=A_pr, B_dif=B_dif,
                           amplifier_bandwidth=(averaged_bandwidth(fm.rotor, params) if amplifier == "averaged" else None))
    in_range = [c for c in crit["effective"] if math.isfinite(c["speed_rpm"]) and start_rpm <= c["speed_rpm"] <= end_rpm]
    nearest = min(in_range, key=lambda c: abs(c["speed_rpm"] - peak_rpm)) if in_range else None
    p1 = float(c1[k1]) if a1.size else None
    nearest1 = min(in_range, key=lambda c: abs(c["speed_rpm"] - p1)) if (in_range and p1 is not None) else None

    um = 1e6
    sync = dict(zip(c1.tolist(), (a1 * um).tolist()))
    write_csv(ctx.out / "runup.csv", ["speed_rpm", f"{b_name}_max_amplitude_um", f"{b_name}_1x_forward_um"],
              [[c, a, sync.get(c, float("nan"))] for c, a in zip(centres.tolist(), (amax * um).tolist())])
    write_csv(ctx.out / "critical_speeds.csv", ["kind", "mode", "speed_rpm", "frequency_hz"],
              [["basis", c["mode"], c["speed_rpm"], c["frequency_hz"]] for c in crit["basis"]]
              + [["effective", c["mode"], c["speed_rpm"], c["frequency_hz"]] for c in crit["effective"]])
    png = _plot(ctx.out / "runup.png", machine, b_name, centres, amax, crit, start_rpm, end_rpm, amplifier,
                B_dif if B_dif is not None else machine.B_dif, sync=(c1, a1))
    png_t = _plot_time(ctx.out / "runup_time.png", t, n, y, z, b_name, machine.name)

    touch = {r: int(res[f"{r}.touchdowns"][-1]) for r in machine.retainers}
    summary = {
        "scenario": "runup", "machine": machine.name, "bearing": b_name, "amplifier": amplifier,
        "A_pr": A_pr if A_pr is not None else machine.A_pr, "B_dif": B_dif if B_dif is not None else machine.B_dif,
        "start_rpm": start_rpm, "end_rpm": end_rpm, "ramp_time_s": T,
        "ramp_rate_rpm_per_s": (end_rpm - start_rpm) / T, "bin_rpm": bin_rpm, "imbalance_scale": imbalance_scale,
        "peak_amplitude_um": peak_amp * um, "peak_speed_rpm": peak_rpm,
        "peak_1x_amplitude_um": float(a1[k1]) * um if a1.size else None,
        "peak_1x_speed_rpm": float(c1[k1]) if a1.size else None,
        "critical_speeds_basis_rpm": [c["speed_rpm"] for c in crit["basis"]],
        "critical_speeds_effective_rpm": [c["speed_rpm"] for c in crit["effective"]],
        "critical_speeds": crit,
        "nearest_effective_critical_rpm": nearest["speed_rpm"] if nearest else None,
        "peak_offset_from_critical": (peak_rpm / nearest["speed_rpm"] - 1) if nearest else None,
        "peak_1x_offset_from_critical": (p1 / nearest1["speed_rpm"] - 1) if nearest1 else None,
        "nearest_effective_critical_to_1x_peak_rpm": nearest1["speed_rpm"] if nearest1 else None,
        "retainer_touchdowns": touch,
        "files": {"plots": [png.name, png_t.name], "tables": ["runup.csv", "critical_speeds.csv"]},
    }
    write_summary(ctx.out, summary)
    lines = [f"runup ({machine.name}, {start_rpm:.0f} -> {end_rpm:.0f} rpm in {T:g} s, {amplifier} amplifiers, B_dif {summary['B_dif']:g}):",
             f"  peak amplitude at {b_name}: {peak_amp * um:.2f} um at {peak_rpm:.0f} rpm (A_max per {bin_rpm:g} rpm bin)"
             + (f"; 1x forward whirl {a1[k1] * um:.2f} um at {c1[k1]:.0f} rpm" if a1.size else ""),
             "  critical speeds (forward): basis " + ", ".join(f"{c['speed_rpm']:.0f}" for c in crit["basis"]) + " rpm; "
             "with the loop's effective stiffness " + ", ".join(f"{c['speed_rpm']:.0f}" for c in crit["effective"]) + " rpm"]
    if nearest:
        lines.append(f"  A_max peak {100 * summary['peak_offset_from_critical']:+.1f}% from the critical speed {nearest['speed_rpm']:.0f} rpm"
                     + (f"; 1x peak {100 * summary['peak_1x_offset_from_critical']:+.1f}% from {nearest1['speed_rpm']:.0f} rpm" if nearest1 else ""))
    summary["_lines"] = lines
    return summary


def _plot(png: Path, machine: Machine, b_name, centres, amax, crit, lo, hi, amplifier, B, sync=None) -> Path:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 5.5), dpi=110)
    ax.plot(centres, amax * 1e6, "-", color="k", lw=1.4, label=f"A_max: max amplitude at {b_name} per speed bin")
    if sync is not None and len(sync[0]):
        ax.plot(sync[0], sync[1] * 1e6, "-", color="tab:gray", lw=1.2, label="1x forward whirl (imbalance response)")
    top = float(np.max(amax)) * 1e6 * 1.1
    first = True
    for c in crit["basis"]:
        if lo <= c["speed_rpm"] <= hi * 1.5:
            ax.axvline(c["speed_rpm"], color="tab:blue", ls=":", lw=1.2, label="critical speed, c_n of the file" if first else None)
            first = False
    first = True
    for c in crit["effective"]:
        if math.isfinite(c["speed_rpm"]) and lo <= c["speed_rpm"] <= hi * 1.5:
            ax.axvline(c["speed_rpm"], color="tab:red", ls="--", lw=1.2,
                       label="critical speed, effective PD stiffness k_eff(w)" if first else None)
            ax.annotate(f"mode {c['mode']}: {c['speed_rpm']:.0f} rpm", (c["speed_rpm"], top * 0.05), rotation=90,
                        textcoords="offset points", xytext=(4, 0), fontsize=8, color="tab:red", ha="left", va="bottom")
            first = False
    ax.set_xlim(lo, hi)
    ax.set_ylim(0, top)
    ax.set_xlabel("spin speed (rpm)")
    ax.set_ylabel("A_max (um)")
    ax.set_title(f"{machine.name}: run-up, max amplitude at the {b_name} AMB ({amplifier} amplifiers, B_dif = {B:g})")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    return save(fig, png)


def _plot_time(png: Path, t, n, y, z, b_name, name) -> Path:
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6), dpi=110, sharex=True)
    step = max(1, len(t) // 20000)
    a1.plot(t[::step], y[::step] * 1e6, lw=0.5, label=f"{b_name}.y")
    a1.plot(t[::step], z[::step] * 1e6, lw=0.5, label=f"{b_name}.z")
    a1.set_ylabel("displacement (um)")
    a1.legend(fontsize=8)
    a1.grid(True, alpha=0.3)
    a2.plot(t[::step], n[::step], color="k")
    a2.set_ylabel("speed (rpm)")
    a2.set_xlabel("time (s)")
    a2.grid(True, alpha=0.3)
    a1.set_title(f"{name}: run-up")
    return save(fig, png)
