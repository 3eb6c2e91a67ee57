"""`levitate`: the non-rotating rotor starts resting on the lower axial stop with its coils
de-energised (`start_on_stops` = true on the rotor FMU) and every AMB is switched on at t = 0;
the axial AMB lifts it to the centre while the radial AMBs hold it (the paper's Figures 2-3).

Outputs: levitate.png (three panels over time: the axial position with the stops and the centre
band, the axial coil currents with the bias and the limit, the magnets' net pull against the
rotor's weight), levitate_radial.png (the radial displacements at the magnet sections with the
retainer clearance; only when something loads the rotor radially: a horizontal machine, or a
spinning rotor with `speed_rpm`), levitate.csv (the time series), summary.json: the time to come
within 10% of the initial offset from the centre (and stay there), the overshoot, the final axial
and radial positions, the peak coil current and magnet force, the largest radial excursion and
the retainer touchdowns.
"""

from __future__ import annotations

import numpy as np

from ..cosim import cosimulate
from ..plots import plot_signals, save
from .common import Context, Machine, write_csv, write_summary


def settle_time(t: np.ndarray, x: np.ndarray, band: float) -> float | None:
    """The first time after which |x| stays within `band` to the end (None if it never does)."""
    outside = np.nonzero(np.abs(x) > band)[0]
    if outside.size == 0:
        return float(t[0])
    k = outside[-1] + 1
    return float(t[k]) if k < len(t) else None


def run(ctx: Context, stop_time: float | None = None, speed_rpm: float = 0.0) -> dict:
    machine = Machine(ctx.machine)
    if not machine.axial_names:
        raise ValueError(f"{machine.name} has no axial AMB to levitate on")
    fm = ctx.export()
    T = stop_time or (0.2 if ctx.quick else 0.5)
    radial = [f"{b.name}.{ax}" for b in machine.radial for ax in ("y", "z")]
    axial = machine.axial_names
    record = ([f"{a}.x.position" for a in axial] + [f"{a}.x.plus.current" for a in axial]
              + [f"{a}.x.minus.current" for a in axial] + [f"{a}.x.force" for a in axial]
              + [f"{c}.displacement" for c in radial] + [f"{r}.touchdowns" for r in machine.retainers])
    params: dict = {"start_on_stops": True}
    if speed_rpm:
        w = speed_rpm * np.pi / 30
        params.update({"spin.prescribed": True, "spin.initial_speed": w, "drive.speed": w})
    bar = ctx.bar("levitate")
    res = cosimulate([fm.rotor, fm.amb], stop_time=T, record=record, parameters=params, progress=bar)
    bar.done()
    t = res.time
    um = 1e6

    axial_summary, magnet_force = {}, {}
    for a in machine.axial:
        x = res[f"{a.name}.x.position"]
        x0 = float(x[0])
        tail = t >= 0.9 * T
        ts = settle_time(t, x, 0.1 * abs(x0))
        magnet_force[a.name] = a.magnet_force(x, res[f"{a.name}.x.plus.current"], res[f"{a.name}.x.minus.current"])
        axial_summary[a.name] = {
            "initial_position_um": x0 * um,
            "time_to_10pct_of_centre_s": ts,
            "overshoot_um": float(max(0.0, np.max(x) if x0 < 0 else -np.min(x))) * um,
            "final_position_um": float(np.mean(x[tail])) * um,
            "max_coil_current_A": float(max(np.max(res[f"{a.name}.x.plus.current"]), np.max(res[f"{a.name}.x.minus.current"]))),
            "max_magnet_force_N": float(np.max(magnet_force[a.name])),
            "final_magnet_force_N": float(np.mean(magnet_force[a.name][tail])),
        }
    tail = t >= 0.9 * T
    radial_summary = {}
    for b in machine.radial:
        y, z = res[f"{b.name}.y.displacement"], res[f"{b.name}.z.displacement"]
        r = np.hypot(y, z)
        radial_summary[b.name] = {"final_y_um": float(np.mean(y[tail])) * um, "final_z_um": float(np.mean(z[tail])) * um,
                                  "max_excursion_um": float(np.max(r)) * um}
    touchdowns = {r: int(res[f"{r}.touchdowns"][-1]) for r in machine.retainers}
    clearance = min(machine.retainer_clearance.values())
    # One axial AMB carries the whole rotor: its magnets' pull must come to the weight.
    weight = machine.mass * machine.gravity if machine.vertical and len(machine.axial) == 1 else None

    plots = [_plot_liftoff(ctx.out / "levitate.png", machine, t, res, magnet_force, axial_summary, weight)]
    radially_loaded = bool(speed_rpm) or not machine.vertical
    if radially_loaded:
        why = f"at {speed_rpm:g} rpm" if speed_rpm else "horizontal, under its weight"
        plots.append(plot_signals(t, {f"{c}": res[f"{c}.displacement"] for c in radial}, ctx.out / "levitate_radial.png",
                                  ylabel="radial displacement at the magnet (um)", scale=um,
                                  title=f"{machine.name} ({why}): radial displacements during levitation (retainer clearance dotted)",
                                  hlines=[clearance * um, -clearance * um]))
    cols = [n for n in record if not n.endswith(".touchdowns")]
    series = {n: res[n] for n in cols} | {f"{a}.x.magnet_force": f for a, f in magnet_force.items()}
    write_csv(ctx.out / "levitate.csv", ["time_s", *series], (([float(t[k])] + [float(v[k]) for v in series.values()]) for k in range(len(t))))

    summary = {
        "scenario": "levitate", "machine": machine.name, "stop_time_s": T, "speed_rpm": speed_rpm,
        "axial": axial_summary, "radial": radial_summary, "weight_N": weight,
        "max_radial_excursion_um": max(v["max_excursion_um"] for v in radial_summary.values()),
        "retainer_clearance_um": clearance * um, "retainer_touchdowns": touchdowns,
        "files": {"plots": [p.name for p in plots], "table": "levitate.csv"},
    }
    write_summary(ctx.out, summary)
    lines = [f"levitate ({machine.name}, {T:g} s):"]
    for a, v in axial_summary.items():
        ts = v["time_to_10pct_of_centre_s"]
        lines.append(f"  {a}: from {v['initial_position_um']:.1f} um, within 10% of the centre after "
                     f"{'never' if ts is None else f'{ts * 1e3:.1f} ms'}, overshoot {v['overshoot_um']:.1f} um, "
                     f"final {v['final_position_um']:.3f} um; peak coil current {v['max_coil_current_A']:.2f} A, "
                     f"peak pull {v['max_magnet_force_N']:.0f} N" + (f" (weight {weight:.1f} N)" if weight else ""))
    radial_line = (f"  radial: max excursion {summary['max_radial_excursion_um']:.3f} um (retainer clearance {clearance * um:.0f} um)"
                   if radially_loaded else
                   "  radial: nothing loads a vertical rotor radially at standstill (runup spins it up)")
    lines.append(f"{radial_line}, touchdowns {sum(touchdowns.values())}")
    summary["_lines"] = lines
    return summary


def _plot_liftoff(png, machine: Machine, t, res, magnet_force: dict, axial_summary: dict, weight: float | None):
    """Position, coil currents and force of every axial AMB over the lift-off, one panel each:
    the first four times the settling time (levitate.csv has the whole run)."""
    import matplotlib.pyplot as plt

    um = 1e6
    settled = [v["time_to_10pct_of_centre_s"] for v in axial_summary.values()]
    window = float(t[-1]) if None in settled else min(float(t[-1]), max(0.02, 4 * max(settled)))
    fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(10, 9), dpi=110, sharex=True)
    a3.set_xlim(0.0, window)
    for a in machine.axial:
        x = res[f"{a.name}.x.position"] * um
        a1.plot(t, x, lw=1.2, label=f"{a.name}.x.position")
        x0 = axial_summary[a.name]["initial_position_um"]
        a1.axhspan(-0.1 * abs(x0), 0.1 * abs(x0), color="tab:green", alpha=0.12, lw=0)
        for stop, name in ((-a.lower_stop, "lower stop"), (a.upper_stop, "upper stop")):
            a1.axhline(stop * um, color="k", ls="--", lw=0.8)
            a1.annotate(name, (window, stop * um), textcoords="offset points", xytext=(-4, 3 if stop < 0 else -11),
                        ha="right", fontsize=8)
        a2.plot(t, res[f"{a.name}.x.plus.current"], lw=1.0, label=f"{a.name}: upper magnet (+)")
        a2.plot(t, res[f"{a.name}.x.minus.current"], lw=1.0, label=f"{a.name}: lower magnet (-)")
        a2.axhline(a.magnet.I0, color="k", ls=":", lw=0.8)
        a2.axhline(a.magnet.Imax, color="k", ls="--", lw=0.8)
        a3.plot(t, magnet_force[a.name], lw=1.2, label=f"{a.name}: magnets' pull, up (from the currents and the gaps)")
        a3.plot(t, res[f"{a.name}.x.force"], lw=0.8, alpha=0.8, label=f"{a.name}.x.force: net (magnets, stops, weight)")
    a1.axhline(0.0, color="k", ls=":", lw=0.8)
    a1.set_ylabel("axial position (um)")
    a1.set_title(f"{machine.name}: lift-off from the lower axial stop, AMBs on at t = 0\n"
                 f"(green: within 10% of the start offset; the first {window * 1e3:.0f} ms of {float(t[-1]):g} s)", fontsize=11)
    a2.set_ylabel("axial coil current (A)")
    a2.set_title(f"coil currents (dotted: bias I0 = {machine.axial[0].magnet.I0:g} A, dashed: Imax = {machine.axial[0].magnet.Imax:g} A)", fontsize=10)
    if weight is not None:
        a3.axhline(weight, color="k", ls=":", lw=1.0, label=f"weight m g = {weight:.1f} N")
    a3.axhline(0.0, color="k", lw=0.5)
    a3.set_ylabel("axial force (N)")
    a3.set_xlabel("time (s)")
    for ax in (a1, a2, a3):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    return save(fig, png)
