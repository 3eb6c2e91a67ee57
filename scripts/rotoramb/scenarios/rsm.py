"""The RSM fault experiments of the paper (section III, second part), at the rated speed 3600 rpm
with the prescribed-speed mode, the rotor levitated and centred from the start; the paper's
Table 1 and Table 2 values are written beside ours (docs/scenarios.md explains the differences):

- `rsm-imbalance` (Table 1): the 60 Hz (1x) amplitude at the four radial AMBs with the one-sided
  imbalance of the machine file, with the generator rotor's imbalance doubled (a change confined
  to the generator), turned by 180 degrees (a multidirectional imbalance, the paper's second row),
  and alone (the turbocompressor's eccentricity removed: what the generator's imbalance gives at
  each AMB, so how much of a generator change reaches the turbocompressor through the clutch);
  each a machine file written into the output folder;
- `rsm-stiffness` (Table 2, Figure 7): the weakened element's rotational rigidity 1e8 N m/rad
  (nominal) and 1e3 N m/rad (`weak_element.rotational_stiffness`, set before initialisation: the
  modal basis is rebuilt), with the file's imbalance and with it only beyond the joint; the 1x
  amplitudes at the AMBs, the spectrum at AMB2, and the forward critical speeds of both rotors
  (`fmu-export modes`) next to the running speed;
- `rsm-axis-failure` (Figures 8-9): the y axis of AMB1 stops producing force at t_fail
  (`AMB1.y.fault.no_force` on both FMUs: the controller's commands drop to zero and the rotor
  FMU's axis gives no force), and, second case, the whole of AMB1 (y and z); spectra at AMB1 (y)
  and orbits before and after, subsynchronous content, retainer touchdowns, and the lowest mode of
  the rotor without that bearing (`fmu-export modes` with its support stiffness ~0).

The 1x amplitude is the lock-in amplitude |2 mean(y e^{-i phi})| over whole revolutions (phi the
spin angle), which is the spectrum's 60 Hz line without leakage.
"""

from __future__ import annotations

import copy
import math

import numpy as np

from .. import fmus
from ..cosim import cosimulate
from ..plots import plot_orbit, read_critical, save
from .common import Context, Machine, quantity, write_csv, write_machine, write_summary
from .signatures import subsync_rms

PAPER_TABLE1 = {"one-sided imbalance": (9.0, 8.0, 9.0, 10.0), "changed imbalance in the generator rotor": (13.0, 6.0, 9.0, 10.0)}
"""The paper's Table 1: 60 Hz amplitudes (um) at AMB 1-4 of its RSM."""

PAPER_TABLE2 = {"initial rigidity": (26.0, 17.0), "changed rigidity": (34.0, 213.0)}
"""The paper's Table 2: 60 Hz amplitudes (um) at the generator's AMB 1 and AMB 2, rigidity 1e8 -> 1e3 N m."""

FREE_SUPPORT = 1.0
"""Support stiffness (N/m) that stands for a failed bearing in the modal basis of `fmu-export modes`."""


def _steady(ctx: Context, machine_path, label: str, stop_time: float, params: dict | None = None,
            extra_record: list[str] = ()):
    m = Machine(machine_path)
    fm = ctx.export(machine_path)
    w = m.rated_speed or 3600 * math.pi / 30
    p = {"spin.prescribed": True, "spin.initial_speed": w, "drive.speed": w}
    p.update(params or {})
    record = ["spin.angle"] + [f"{b.name}.{ax}.displacement" for b in m.radial for ax in ("y", "z")] \
        + [f"{r}.touchdowns" for r in m.retainers] + list(extra_record)
    bar = ctx.bar(label)
    res = cosimulate([fm.rotor, fm.amb], stop_time=stop_time, record=record, parameters=p, progress=bar)
    bar.done()
    return m, res


def lockin(t, phi, y, t0: float, t1: float) -> complex:
    """2 mean(y e^{-i phi}) over the whole revolutions inside [t0, t1]: the complex 1x component."""
    sel = (t >= t0) & (t <= t1)
    ph = phi[sel]
    n_rev = math.floor((ph[-1] - ph[0]) / (2 * math.pi))
    keep = ph - ph[0] < n_rev * 2 * math.pi
    return complex(2 * np.mean(y[sel][keep] * np.exp(-1j * ph[keep])))


def lockin_1x(t, phi, y, t0: float, t1: float) -> float:
    """|2 mean(y e^{-i phi})| over the whole revolutions inside [t0, t1]."""
    return abs(lockin(t, phi, y, t0, t1))


def spectrum(t, y, t0: float, t1: float, pad: int = 1):
    """Single-sided amplitude spectrum (Hann window, amplitude-corrected) of y over [t0, t1];
    `pad` > 1 zero-pads to pad times the length (a finer grid for locating a peak)."""
    sel = (t >= t0) & (t < t1)
    x = y[sel] - np.mean(y[sel])
    n = len(x)
    win = np.hanning(n)
    f = np.fft.rfftfreq(pad * n, d=float(t[1] - t[0]))
    a = 2 * np.abs(np.fft.rfft(x * win, pad * n)) / win.sum()
    return f, a


def dominant_frequency(f: np.ndarray, a: np.ndarray) -> float:
    """The frequency of the largest line above DC."""
    sel = f > 0
    return float(f[sel][np.argmax(a[sel])])


def _plot_spectra(png, curves: dict, title: str, fmax: float = 200.0):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 5), dpi=110)
    for (label, (f, a)), color in zip(curves.items(), ("m", "k", "tab:blue", "tab:red")):
        sel = f <= fmax
        ax.plot(f[sel], a[sel] * 1e6, color=color, lw=1.1, label=label)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("amplitude (um)")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return save(fig, png)


def _generator_range(m: Machine) -> tuple[float, float]:
    """x range of the rotor after the clutch (the first elastic connection that carries no axial
    force, else the last elastic connection): the generator rotor of the RSM."""
    conns = [c for c in m.raw.get("connection", []) if c.get("kind") == "elastic"]
    clutch = next((c for c in conns if c.get("transmits_axial_force") is False), conns[0] if conns else None)
    if clutch is None:
        raise ValueError(f"{m.name} has no elastic connection between two rotors")
    return end_of_section(m, clutch["after"]), m.length


def end_of_section(m: Machine, name: str) -> float:
    """x (m) where the named section ends (where a connection after it sits)."""
    x = 0.0
    for sec in m.raw["section"]:
        x += quantity(sec["length"])
        if sec.get("name") == name:
            return x
    raise ValueError(f"no section {name!r}")


def scaled_imbalance(raw: dict, lo: float, hi: float, factor: float, label: str) -> dict:
    """A copy of the machine file whose eccentricity over [lo, hi] is `factor` times the file's:
    each imbalance entry's overlap with [lo, hi] gets an added entry of (factor - 1) e."""
    out = copy.deepcopy(raw)
    extra = []
    for imb in raw.get("imbalance", []):
        if "e1" not in imb and "e2" not in imb:
            continue
        a, b = max(quantity(imb["from"]), lo), min(quantity(imb["to"]), hi)
        if b > a:
            extra.append({"name": f"{imb.get('name', 'imbalance')}-{label}", "from": a, "to": b,
                          "e1": (factor - 1) * quantity(imb.get("e1", 0.0)), "e2": (factor - 1) * quantity(imb.get("e2", 0.0))})
    out["imbalance"] = list(out.get("imbalance", [])) + extra
    return out


def imbalance_cases(m0: Machine) -> dict[str, tuple[str, float, float, float]]:
    """Table 1's cases: name -> (file label, x from, x to, factor on the eccentricity there)."""
    x0, x1 = _generator_range(m0)
    return {"one-sided imbalance": ("", 0.0, 0.0, 1.0),
            "generator imbalance x2": ("gen-x2", x0, x1, 2.0),
            "generator imbalance turned 180 deg": ("gen-turned", x0, x1, -1.0),
            "generator imbalance alone": ("gen-alone", 0.0, x0, 0.0)}


PAPER_ROW_OF_CASE = {"one-sided imbalance": "one-sided imbalance",
                     "generator imbalance turned 180 deg": "changed imbalance in the generator rotor"}
"""Which of the paper's Table 1 rows each of our cases stands beside (the paper's second row is its
multidirectional case: the generator's imbalance directions changed)."""


def _case_machine(ctx: Context, m0: Machine, label: str, lo: float, hi: float, factor: float):
    if not label:
        return m0.path
    raw = scaled_imbalance(m0.raw, lo, hi, factor, label)
    raw["name"] = f"{m0.name}-{label}"
    return write_machine(raw, ctx.out / f"machine-{label}.toml")


def _one_x(m: Machine, res, t0: float, t1: float) -> dict[str, complex]:
    return {b.name: lockin(res.time, res["spin.angle"], res[f"{b.name}.y.displacement"], t0, t1) for b in m.radial}


def superposition_residual(one_sided: dict, doubled: dict, alone: dict) -> dict[str, float]:
    """|X(gen x2) - X(one-sided) - X(gen alone)| / |X(gen alone)| per AMB: zero for a linear response."""
    return {k: abs(doubled[k] - one_sided[k] - alone[k]) / abs(alone[k]) for k in alone}


def run_imbalance(ctx: Context, amplifier: str = "switching") -> dict:
    """Table 1; amplifier: "switching" (the paper's) or "averaged" (deterministic, for checks)."""
    m0 = Machine(ctx.machine)
    T = 0.6 if ctx.quick else 1.5
    settle = 0.3 if ctx.quick else 0.5
    names = [b.name for b in m0.radial]
    x0, x1 = _generator_range(m0)
    phasors, files = {}, {}
    for case, (label, lo, hi, factor) in imbalance_cases(m0).items():
        path = _case_machine(ctx, m0, label, lo, hi, factor)
        files[case] = path.name
        m, res = _steady(ctx, path, f"rsm-imbalance: {case}", T, params={"amplifier.averaged": amplifier == "averaged"})
        phasors[case] = _one_x(m, res, settle, T)
    table = {c: {n: abs(x) * 1e6 for n, x in ph.items()} for c, ph in phasors.items()}
    ratio = {c: {n: table[c][n] / table["one-sided imbalance"][n] for n in names} for c in table}
    alone = table["generator imbalance alone"]
    paper = {c: dict(zip(names, PAPER_TABLE1[row])) for c, row in PAPER_ROW_OF_CASE.items() if len(names) == 4}
    rows = [[c] + [table[c][n] for n in names] + [ratio[c][n] for n in names]
            + [paper.get(c, {}).get(n, "") for n in names] for c in table]
    write_csv(ctx.out / "table1.csv", ["case"] + [f"{n}_1x_um" for n in names] + [f"{n}_ratio_to_one_sided" for n in names]
              + [f"{n}_paper_um" for n in names], rows)
    summary = {"scenario": "rsm-imbalance", "machine": m0.name, "speed_rpm": m0.rated_speed * 30 / math.pi,
               "amplitudes_1x_um": table, "ratio_to_one_sided": ratio,
               "phase_1x_deg": {c: {n: math.degrees(np.angle(x)) for n, x in ph.items()} for c, ph in phasors.items()},
               "paper_table1_um": {row: dict(zip(names, v)) for row, v in PAPER_TABLE1.items()} if len(names) == 4 else {},
               "paper_row_of_case": PAPER_ROW_OF_CASE,
               "superposition_residual": superposition_residual(phasors["one-sided imbalance"], phasors["generator imbalance x2"],
                                                                phasors["generator imbalance alone"]),
               "generator_share_at_amb": {n: alone[n] / max(alone.values()) for n in names},
               "generator_range_m": [x0, x1], "files": {"table": "table1.csv", "machines": files}}
    write_summary(ctx.out, summary)
    summary["_lines"] = _table1_lines(m0.name, names, table, paper)
    return summary


def _table1_lines(machine: str, names: list[str], table: dict, paper: dict) -> list[str]:
    lines = [f"rsm-imbalance ({machine}, 1x amplitudes in um, y; the paper's Table 1 in brackets):",
             "  " + " " * 36 + "".join(f"{n:>12s}" for n in names)]
    for case, amps in table.items():
        ref = paper.get(case, {})
        lines.append(f"  {case:36s}" + "".join(f"{amps[n]:6.1f}" + (f" ({ref[n]:3.0f})" if n in ref else " " * 6) for n in names))
    return lines


def forward_critical_speeds(machine_path, work, max_rpm: float) -> list[float]:
    """Forward critical speeds (rpm) below max_rpm of the machine's modal basis (`fmu-export modes`)."""
    rep = fmus.export_modes(machine_path, work)
    return [c["speed_rpm"] for c in read_critical(rep.critical) if c["whirl"] == "forward" and c["speed_rpm"] <= max_rpm]


def mode_frequencies(machine_path, work) -> list[float]:
    """The natural frequencies (Hz) of the machine's modal basis on its support springs."""
    rep = fmus.export_modes(machine_path, work)
    rows = np.genfromtxt(rep.modes, delimiter=",", names=True, dtype=None, encoding="utf-8")
    return [float(r["frequency_hz"]) for r in np.atleast_1d(rows)]


def bracket(speeds: list[float], rated: float) -> tuple[float | None, float | None]:
    """The highest speed below `rated` and the lowest above it (None where there is none)."""
    below = [n for n in speeds if n <= rated]
    above = [n for n in speeds if n > rated]
    return (max(below) if below else None, min(above) if above else None)


def _rpm(n: float | None) -> str:
    return "-" if n is None else f"{n:.0f} rpm"


def _with_connection(m0: Machine, joint: str, stiffness: float, name: str) -> dict:
    raw = copy.deepcopy(m0.raw)
    raw["name"] = name
    next(c for c in raw["connection"] if c.get("name") == joint)["rotational_stiffness"] = stiffness
    return raw


def _rigidity_runs(ctx: Context, path, joint: str, rigidities: dict[str, float], T: float, settle: float, label: str):
    """{case: {AMB: 1x um}} and {case: AMB2's spectrum} with the joint at each rigidity."""
    table, spectra = {}, {}
    for case, k in rigidities.items():
        m, res = _steady(ctx, path, f"rsm-stiffness: {case}{label}", T, {f"{joint}.rotational_stiffness": k})
        table[case] = {n: abs(x) * 1e6 for n, x in _one_x(m, res, settle, T).items()}
        spectra[f"{case} ({k:.0e} N m/rad)"] = spectrum(res.time, res[f"{m.radial[1].name}.y.displacement"], settle, T)
    return table, spectra


def run_stiffness(ctx: Context, joint: str = "weak_element", weakened: float = 1e3) -> dict:
    m0 = Machine(ctx.machine)
    T = 0.6 if ctx.quick else 1.5
    settle = 0.3 if ctx.quick else 0.5
    nominal = next(quantity(c["rotational_stiffness"]) for c in m0.raw["connection"] if c.get("name") == joint)
    rigidities = {"initial rigidity": nominal, "changed rigidity": weakened}
    rated = m0.rated_speed * 30 / math.pi
    names = [b.name for b in m0.radial]
    gen = names[:2]  # AMB1, AMB2: the generator's (x up, the first two listed)
    table, spectra = _rigidity_runs(ctx, m0.path, joint, rigidities, T, settle, "")
    x_joint = end_of_section(m0, next(c["after"] for c in m0.raw["connection"] if c.get("name") == joint))
    beyond = _case_machine(ctx, m0, "beyond-joint", 0.0, x_joint, 0.0)
    table_beyond, _ = _rigidity_runs(ctx, beyond, joint, rigidities, T, settle, ", imbalance beyond the joint")
    critical = {}
    for case, k in rigidities.items():
        tag = case.split()[0]
        path = write_machine(_with_connection(m0, joint, k, f"{m0.name}-{tag}-rigidity"), ctx.out / "modes" / f"{tag}.toml")
        critical[case] = forward_critical_speeds(path, path.parent / tag, 1.5 * rated)
    paper = {c: dict(zip(gen, v)) for c, v in PAPER_TABLE2.items()}
    ratio = {n: table["changed rigidity"][n] / table["initial rigidity"][n] for n in names}
    ratio_beyond = {n: table_beyond["changed rigidity"][n] / table_beyond["initial rigidity"][n] for n in names}
    write_csv(ctx.out / "table2.csv", ["case", "imbalance", "rotational_stiffness_N_m_per_rad"] + [f"{n}_1x_um" for n in names]
              + [f"{n}_paper_um" for n in gen],
              [[c, "file", rigidities[c]] + [table[c][n] for n in names] + [paper[c][n] for n in gen] for c in table]
              + [[c, f"x > {x_joint:g} m only", rigidities[c]] + [table_beyond[c][n] for n in names] + ["", ""] for c in table_beyond])
    png = _plot_spectra(ctx.out / f"spectrum_{gen[1]}.png", spectra, f"{m0.name}: spectrum at {gen[1]} (y), weakened element")
    around = {c: bracket(v, rated) for c, v in critical.items()}
    summary = {"scenario": "rsm-stiffness", "machine": m0.name, "joint": joint, "joint_position_m": x_joint,
               "nominal_N_m_per_rad": nominal, "weakened_N_m_per_rad": weakened, "speed_rpm": rated,
               "amplitudes_1x_um": table, "ratio_changed_to_initial": ratio,
               "amplitudes_1x_um_imbalance_beyond_joint": table_beyond, "ratio_changed_to_initial_imbalance_beyond_joint": ratio_beyond,
               "paper_table2_um": paper, "paper_ratio_changed_to_initial": {n: paper["changed rigidity"][n] / paper["initial rigidity"][n] for n in gen},
               "forward_critical_speeds_rpm": critical, "critical_speeds_around_rated_rpm": around,
               "files": {"table": "table2.csv", "plot": png.name, "machine": beyond.name}}
    write_summary(ctx.out, summary)
    summary["_lines"] = _table2_lines(summary, names, gen)
    return summary


def _table2_lines(s: dict, names: list[str], gen: list[str]) -> list[str]:
    paper, table = s["paper_table2_um"], s["amplitudes_1x_um"]
    lines = [f"rsm-stiffness ({s['machine']}, {s['joint']} {s['nominal_N_m_per_rad']:.0e} -> {s['weakened_N_m_per_rad']:.0e} N m/rad, "
             "1x amplitudes in um, y; the paper's Table 2 in brackets):"]
    for case, amps in table.items():
        lines.append(f"  {case:18s}" + "".join(f"  {n} {amps[n]:6.1f} ({paper[case][n]:3.0f})" for n in gen)
                     + "".join(f"  {n} {amps[n]:6.1f}" for n in names[2:]))
    lines.append("  ratio changed/initial: " + ", ".join(
        f"{n} {s['ratio_changed_to_initial'][n]:.2f} (paper {s['paper_ratio_changed_to_initial'][n]:.1f})" for n in gen))
    beyond = s["ratio_changed_to_initial_imbalance_beyond_joint"]
    lines.append(f"  imbalance only beyond the joint (x > {s['joint_position_m']:g} m): ratio changed/initial "
                 + ", ".join(f"{n} {beyond[n]:.2f}" for n in names))
    lines.append(f"  forward critical speeds below / above the rated {s['speed_rpm']:.0f} rpm: " + ", ".join(
        f"{c} {_rpm(lo)} / {_rpm(hi)}" for c, (lo, hi) in s["critical_speeds_around_rated_rpm"].items()))
    return lines


def failure_cases(b: str, tf: float) -> dict[str, dict]:
    """The axis failure of the paper (`<b>.y`) and the failure of the whole bearing (y and z)."""
    y = {f"{b}.y.fault.no_force": True, f"{b}.y.fault.t_fail": tf}
    z = {f"{b}.z.fault.no_force": True, f"{b}.z.fault.t_fail": tf}
    return {f"{b}.y fails": y, f"{b} fails (y and z)": {**y, **z}}


def free_bearing_modes(ctx: Context, m0: Machine, bearing: str) -> list[float]:
    """Natural frequencies (Hz) of the rotor without `bearing` (its support stiffness ~0) that lie
    below the intact rotor's lowest mode: the modes the failure creates."""
    raw = copy.deepcopy(m0.raw)
    raw["name"] = f"{m0.name}-without-{bearing}"
    next(b for b in raw["radial_amb"] if b["name"] == bearing)["support_stiffness"] = FREE_SUPPORT
    path = write_machine(raw, ctx.out / "modes" / f"without-{bearing}.toml")
    intact = mode_frequencies(m0.path, ctx.out / "modes" / "intact")
    return [f for f in mode_frequencies(path, ctx.out / "modes" / f"without-{bearing}") if f < 0.99 * intact[0]]


def failure_signature(m: Machine, res, b: str, settle: float, tf: float, T: float) -> dict:
    """1x, subsynchronous RMS and dominant frequency of <b>.y before and after the failure, the
    largest excursion after it and the retainer touchdowns after it."""
    t, y, z = res.time, res[f"{b}.y.displacement"], res[f"{b}.z.displacement"]
    after0 = tf + 0.25 * (T - tf)
    f_rot = m.rated_speed / (2 * math.pi)
    h = float(t[1] - t[0])
    sel_b, sel_a = (t >= settle) & (t < tf), t >= after0
    spec_a = spectrum(t, y, after0, T, pad=8)
    touch_at_fail = {r: int(res[f"{r}.touchdowns"][np.searchsorted(t, tf)]) for r in m.retainers}
    return {"amplitude_1x_before_um": lockin_1x(t, res["spin.angle"], y, settle, tf) * 1e6,
            "amplitude_1x_after_um": lockin_1x(t, res["spin.angle"], y, after0, T) * 1e6,
            "subsync_rms_before_um": subsync_rms(y[sel_b], h, f_rot) * 1e6,
            "subsync_rms_after_um": subsync_rms(y[sel_a], h, f_rot) * 1e6,
            "dominant_frequency_before_hz": dominant_frequency(*spectrum(t, y, settle, tf, pad=8)),
            "dominant_frequency_after_hz": dominant_frequency(*spec_a),
            "max_y_after_um": float(np.max(np.abs(y[sel_a]))) * 1e6,
            "max_radius_after_um": float(np.max(np.hypot(y[sel_a], z[sel_a]))) * 1e6,
            "retainer_touchdowns_after_failure": {r: int(res[f"{r}.touchdowns"][-1]) - n for r, n in touch_at_fail.items()},
            "window_before_s": [settle, tf], "window_after_s": [after0, T]}


FAILURE_COLUMNS = ("amplitude_1x_before_um", "amplitude_1x_after_um", "subsync_rms_before_um", "subsync_rms_after_um",
                   "dominant_frequency_before_hz", "dominant_frequency_after_hz", "max_y_after_um", "max_radius_after_um")


def run_axis_failure(ctx: Context, bearing: str | None = None, t_fail: float | None = None) -> dict:
    m0 = Machine(ctx.machine)
    b = bearing or m0.radial[0].name
    T = 2.0 if ctx.quick else 4.0
    tf = t_fail if t_fail is not None else T / 4
    settle = min(0.3, tf / 2)
    clearance = min(m0.retainer_clearance.values())
    expected = free_bearing_modes(ctx, m0, b)
    cases, orbit_cols, orbit_data, plots = {}, ["time_s"], [], []
    for case, params in failure_cases(b, tf).items():
        m, res = _steady(ctx, m0.path, f"rsm-axis-failure: {case}", T, params)
        sig = failure_signature(m, res, b, settle, tf, T)
        cases[case] = sig
        t, y, z = res.time, res[f"{b}.y.displacement"], res[f"{b}.z.displacement"]
        slug = "y" if case.endswith(".y fails") else "yz"
        (w0, w1), (a0, a1) = sig["window_before_s"], sig["window_after_s"]
        plots.append(_plot_spectra(ctx.out / f"spectrum_{b}_{slug}.png",
                                   {"before the failure": spectrum(t, y, w0, w1), "after the failure": spectrum(t, y, a0, a1)},
                                   f"{m.name}: spectrum at {b} (y) before and after: {case}").name)
        for label, sel in (("before", (t >= w0) & (t < w1)), ("after", t >= a0)):
            plots.append(plot_orbit(y[sel], z[sel], ctx.out / f"orbit_{b}_{slug}_{label}.png", clearance=clearance,
                                    title=f"{m.name}: orbit at {b} {label} the failure ({case})").name)
        if not orbit_data:
            orbit_data.append(t)
        orbit_cols += [f"{b}_y_m ({case})", f"{b}_z_m ({case})"]
        orbit_data += [y, z]
    write_csv(ctx.out / "orbit.csv", orbit_cols, zip(*(a.tolist() for a in orbit_data)))
    write_csv(ctx.out / "axis_failure.csv", ["case"] + list(FAILURE_COLUMNS) + ["touchdowns_after_failure"],
              [[c] + [s[k] for k in FAILURE_COLUMNS] + [sum(s["retainer_touchdowns_after_failure"].values())] for c, s in cases.items()])
    summary = {"scenario": "rsm-axis-failure", "machine": m0.name, "bearing": b, "t_fail_s": tf, "stop_time_s": T,
               "retainer_clearance_um": clearance * 1e6, "cases": cases,
               "modes_created_by_the_failure_hz": expected,
               "paper": "Figures 8-9: contact with the retainer along 0y at AMB 1, maximum amplitude, the response "
                        "shifted to lower frequencies with 'rattling'",
               "files": {"plots": plots, "table": "axis_failure.csv", "orbits": "orbit.csv"}}
    write_summary(ctx.out, summary)
    lines = [f"rsm-axis-failure ({m0.name}, failure at {tf:g} s; the rotor without {b} has new modes at "
             + ", ".join(f"{f:.2f}" for f in expected) + " Hz):"]
    for case, s in cases.items():
        lines.append(f"  {case}: 1x at {b}.y {s['amplitude_1x_before_um']:.1f} -> {s['amplitude_1x_after_um']:.1f} um; "
                     f"subsynchronous RMS {s['subsync_rms_before_um']:.2f} -> {s['subsync_rms_after_um']:.1f} um; "
                     f"dominant frequency {s['dominant_frequency_before_hz']:.1f} -> {s['dominant_frequency_after_hz']:.2f} Hz; "
                     f"max |y| {s['max_y_after_um']:.0f} um (retainer clearance {clearance * 1e6:.0f} um); "
                     f"touchdowns {sum(s['retainer_touchdowns_after_failure'].values())}")
    summary["_lines"] = lines
    return summary
