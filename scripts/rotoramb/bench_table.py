"""The table of scripts/bench: reads the raw lines the benches wrote into out/bench/ (ours.txt from
rotor-model/benches/ross_cases.rs, ross.txt from bench_ross.py, fmu.txt from
tests/benches/fmu_suite.rs, fmpy.txt from bench_fmpy.py, profile.txt from bench_profile.py,
analysis.txt from linear/benches/linear.rs, analysis_cosim.txt from the co-simulated map and
diagnosis.txt from bench_diagnosis.py), prints
one markdown table with a header (machine, versions, date, the machine's load over the run) and
the checks, writes it to out/bench/table.md (and the README's speed table, whichever of its rows
were measured, to out/bench/readme.md), and exits non-zero when a check fails (natural
frequencies against ROSS, linear response amplitudes against ROSS).

Each row: the median, the spread of the runs (fastest to slowest), the instruction count
(callgrind, bench_profile.py), the reference and ratio, the target, and what the rest of the
machine did while the row was timed (other processes' CPU time in cores, the stolen share of the
CPU time, the load average: machine_load.py, tests/src/load.rs). A row measured while other
processes used more than BUSY_CORES of a core, or with more than BUSY_STEAL_PCT % stolen, is
marked busy, and the table ends with a warning naming them: their times are depressed, their
instruction counts are not.

    python3 scripts/rotoramb/bench_table.py <out dir> <machine> <ours version> <ROSS note> <date> <FMPy version> <load note>
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

FREQUENCY_TOLERANCE = 1e-3
# The linear response's 1x amplitudes and phases at both disks, ours against ROSS (docs/benchmarks.md):
# "same modes" are ROSS's Newmark on the pseudo-modal basis with our 14 modes per plane and the exact
# steady state of that reduced model; "full" are ROSS's lsim and steady state of the 294-dof model,
# which add the truncation to 14 of 98 modes per plane (3e-3 here). On linear bearings at a steady
# speed ours is the exact flow of the modal equations, whatever the step: the default (100 us) and
# the fine (10 us) runs are 3e-6 and 1e-6 rad off the exact reduced steady state, what is left of the
# start transient in the fit over the last 0.25 s (limit 5e-5); ROSS's trapezoidal rule at 1e-4 s is
# 5e-4 in amplitude and 1e-3 rad in phase off it. So both runs check that the two codes integrate the
# same model, and the default run is the error a user gets at the default step.
TOLERANCES = {  # (amplitude relative, phase rad) per (our run, ROSS path)
    ("fine", "steady_reduced"): (5e-5, 5e-5),
    ("fine", "pseudomodal"): (2e-3, 3e-3),
    ("fine", "steady_full"): (5e-3, 5e-3),
    ("fine", "default"): (5e-3, 5e-3),
    ("default", "steady_reduced"): (5e-5, 5e-5),
    ("default", "pseudomodal"): (2e-3, 3e-3),
    ("default", "steady_full"): (5e-3, 5e-3),
    ("default", "default"): (5e-3, 5e-3),
}
BUSY_CORES = 0.1
BUSY_STEAL_PCT = 2.0
TARGETS = {"modal": 20.0, "campbell": 20.0, "linear": 20.0, "test-stand": 50.0, "rsm": 10.0, "fmpy": 3.0}
# Issue 19's target: the FMI 3.0 pair within 5 % of the FMI 2.0 pair's real-time factor.
FMI3_RATIO = 0.95
# Issue 4's targets with the averaged amplifier.
AVERAGED_TARGETS = {"test-stand": 100.0, "rsm": 20.0}


def parse(path: Path) -> list[tuple[str, dict[str, str]]]:
    if not path.exists():
        return []
    rows = []
    for line in path.read_text().splitlines():
        if not line.strip():
            continue
        kind, *fields = line.split()
        rows.append((kind, dict(f.split("=", 1) for f in fields if "=" in f)))
    return rows


def find(rows, kind, **keys):
    return next((r for k, r in rows if k == kind and all(r.get(a) == b for a, b in keys.items())), None)


def every(rows, kind, **keys):
    return [r for k, r in rows if k == kind and all(r.get(a) == b for a, b in keys.items())]


def ms(seconds) -> str:
    s = float(seconds)
    return f"{s:.3g} s" if s >= 1.0 else f"{s * 1e3:.3g} ms"


def met(ok: bool) -> str:
    return "met" if ok else "**not met**"


def busy(r: dict | None) -> bool:
    """Whether other processes or the hypervisor took a noticeable share while row `r` ran."""
    if not r or "others" not in r:
        return False
    others, steal = float(r["others"]), float(r["steal"])
    return (others == others and others > BUSY_CORES) or (steal == steal and steal > BUSY_STEAL_PCT)


def machine_note(*rows: dict | None) -> str:
    """The load fields of the rows (ours first, then the reference's), busy ones marked."""
    out = []
    for r in rows:
        if r and "others" in r:
            note = f"others {float(r['others']):.2f} cores, steal {float(r['steal']):.1f}%, load {r['load1']}"
            out.append(f"**busy**: {note}" if busy(r) else note)
    return "; ".join(out)


def kilo(instructions) -> str:
    v = float(instructions)
    return f"{v / 1e3:.1f}k" if v < 1e6 else f"{v / 1e6:.2f}M"


def spread_s(r: dict) -> str:
    return f"{ms(r['min_s'])} - {ms(r['max_s'])}" if "min_s" in r else ""


def spread_rtf(r: dict) -> str:
    return f"{float(r['min_rtf']):.1f}x - {float(r['max_rtf']):.1f}x" if "min_rtf" in r else ""


class Table:
    """Rows of | group | figure | ours | spread | instructions | reference | ratio | target | machine |."""

    def __init__(self):
        self.rows: list[str] = []
        self.notes: list[str] = []
        self.failed = False
        self.busy: list[str] = []

    def row(self, group, figure, ours, reference="", ratio="", target="", spread="", instructions="", load=(), busy_rows=()):
        self.rows.append(f"| {group} | {figure} | {ours} | {spread} | {instructions} | {reference} | {ratio} | {target} | {machine_note(*load)} |")
        if any(busy(r) for r in list(load) + list(busy_rows)):
            self.busy.append(f"{group}: {figure}")

    def lines(self) -> list[str]:
        head = ["| group | figure | ours (median) | spread of the runs | instructions (callgrind) | reference | ratio | target | the machine meanwhile |",
                "|---|---|---:|---:|---:|---:|---:|---|---|"]
        return head + self.rows


def ross_rows(table: Table, ours, ross, profile) -> None:
    for k, o in ours:
        if k == "modal":
            r = find(ross, "modal", case=o["case"])
            dofs = f", ROSS {r['dofs']} dof" if r else ""
            figure = f"modal basis, {o['case']} ({o['elements']} el., our {o['dofs']} dof/plane, K={o['modes']}{dofs}) vs run_modal"
            group = "modal"
        elif k == "campbell":
            r = find(ross, "campbell", case=o["case"], speeds=o["speeds"])
            figure = f"Campbell, {o['case']}, {o['speeds']} speeds 0-4000 rpm vs run_campbell"
            group = "campbell"
        else:
            continue
        key = o["case"] if k == "modal" else f"campbell{o['speeds']}"
        p = find(profile, "profile", case=key)
        ir = kilo(p["ir"]) if p else ""
        if r:
            ratio = float(r["median_s"]) / float(o["median_s"])
            table.row(group, figure, ms(o["median_s"]), f"ROSS {ms(r['median_s'])} ({spread_s(r)})", f"{ratio:.0f}x",
                      f">= 20x: {met(ratio >= TARGETS[group])}", spread_s(o), ir, (o, r))
        else:
            table.row(group, figure, ms(o["median_s"]), "ROSS n/a", spread=spread_s(o), instructions=ir, load=(o,))


def frequency_check(table: Table, ours, ross) -> list[str]:
    out = []
    for k, o in ours:
        if k != "freq":
            continue
        r = find(ross, "freq", case=o["case"], rpm=o["rpm"])
        if not r:
            continue
        w = [float(x) for x in o["w"].split(",")]
        v = [float(x) for x in r["w"].split(",")]
        d = max(abs(a - b) / abs(b) for a, b in zip(w, v)) if len(v) == len(w) else math.inf
        ok = d < FREQUENCY_TOLERANCE
        table.failed |= not ok
        out.append(f"| {o['case']} | {o['rpm']} | {', '.join(f'{x:.2f}' for x in w)} | {', '.join(f'{x:.2f}' for x in v)} | {d:.1e} | {'ok' if ok else 'FAIL'} |")
    if out:
        out = ["", f"Natural frequencies (rad/s), ours against ROSS's first six lateral modes, limit {FREQUENCY_TOLERANCE:g} relative:",
               "", "| rotor | rpm | ours | ROSS | max rel. diff | |", "|---|---:|---|---|---:|---|"] + out
    return out


AMPLITUDES = ("disk1_y", "disk1_z", "disk2_y", "disk2_z")


def angle(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def linear_rows(table: Table, fmu, ross, profile) -> list[str]:
    o = find(fmu, "linear")
    if not o:
        return []
    paths = {r["path"]: r for r in every(ross, "linear")}
    timed = {p: r for p, r in paths.items() if "median_s" in r}
    fastest = min(timed.values(), key=lambda r: float(r["median_s"]), default=None)
    label = {"default": "run_time_response default (lsim, full model)", "pseudomodal": "run_time_response Newmark + pseudo-modal"}
    p = find(profile, "profile", case=o["case"])
    ir = f"{kilo(p['ir_per_step'])} per step" if p else ""
    for path, r in timed.items():
        ratio = float(r["median_s"]) / float(o["median_s"])
        target = f">= 20x (fastest ROSS path): {met(ratio >= TARGETS['linear'])}" if r is fastest else ""
        table.row("linear", f"unbalance response 1 s at 10 kHz, friswell48, rotor FMU (fmi2, K={o['modes']}) vs {label[path]} ({r['modes']} modes)",
                  ms(o["median_s"]), f"ROSS {ms(r['median_s'])} ({spread_s(r)})", f"{ratio:.0f}x", target, spread_s(o), ir, (o, r))
    if not timed:
        table.row("linear", f"unbalance response 1 s at 10 kHz, friswell48, rotor FMU (fmi2, K={o['modes']})", ms(o["median_s"]), "ROSS n/a",
                  spread=spread_s(o), instructions=ir, load=(o,))
    runs = {"default": o}
    fine = find(fmu, "linear_fine")
    if fine:
        runs["fine"] = fine
    out = ["", "Linear response, 1x amplitude (m) and phase (rad) over the last 0.25 s at both disks, ours (default internal step; "
           f"fine: {fine['max_step'] if fine else '-'} s) against ROSS:", "",
           "| ours | ROSS | " + " | ".join(AMPLITUDES) + " | max amplitude diff | max phase diff | limit | |",
           "|---|---|" + "---:|" * len(AMPLITUDES) + "---:|---:|---|---|"]
    for run, values in runs.items():
        out.append(f"| {run} | - | " + " | ".join(f"{float(values['amp_' + a]):.5e}" for a in AMPLITUDES) + " | | | | |")
    for run, values in runs.items():
        for path, r in paths.items():
            da = max(abs(float(values["amp_" + a]) / float(r["amp_" + a]) - 1) for a in AMPLITUDES)
            dp = max(abs(angle(float(values["phase_" + a]) - float(r["phase_" + a]))) for a in AMPLITUDES)
            ta, tp = TOLERANCES[(run, path)]
            ok = da < ta and dp < tp
            table.failed |= not ok
            out.append(f"| {run} | {path} ({r['modes']} modes) | " + " | ".join(f"{float(r['amp_' + a]):.5e}" for a in AMPLITUDES)
                       + f" | {da:.1e} | {dp:.1e} | {ta:g}, {tp:g} rad | {'ok' if ok else 'FAIL'} |")
    return out


def cosim_rows(table: Table, fmu, fmpy, profile) -> None:
    def ir(case, master="rust", amplifier="switching"):
        p = find(profile, "profile", case=case, master=master, amplifier=amplifier)
        return f"{kilo(p['ir_per_step'])} per step" if p else ""

    def rate(o):
        return f"{float(o['median_rtf']):.1f}x real time, {float(o['us_per_step']):.2f} us/step"

    for o in every(fmu, "cosim", group="fmu", amplifier="averaged"):
        name = o["case"]
        target = AVERAGED_TARGETS.get(name)
        table.row("fmu", f"{name}, averaged amplifiers (K={o['modes']}, {o['radial']} radial AMB, retainers), Rust master (fmi crate)",
                  rate(o), "", "", f">= {target:g}x: {met(float(o['median_rtf']) >= target)}" if target else "",
                  spread_rtf(o), ir(name, amplifier="averaged"), (o,))
    for o in every(fmu, "cosim", group="fmu", amplifier="switching"):
        step, name = float(o["us_per_step"]), o["case"]
        target = TARGETS.get(name)
        table.row("fmu", f"{name}, full fidelity (K={o['modes']}, {o['radial']} radial AMB, switching amplifiers, retainers), Rust master (fmi crate)",
                  rate(o), "", "", f">= {target:g}x: {met(float(o['median_rtf']) >= target)}" if target else "",
                  spread_rtf(o), ir(name), (o,))
        for f in every(fmpy, "cosim", case=name):
            ratio = float(f["us_per_step"]) / step
            table.row("fmu", f"{name}, the same through FMPy ({f['master']})", rate(f), "Rust master", f"{ratio:.1f}x slower",
                      f"<= 3x: {met(ratio <= TARGETS['fmpy'])}", spread_rtf(f), ir(name, f["master"]), (f,), busy_rows=(o,))
    for o in every(fmu, "fmi3"):
        ratio = float(o["ratio"])
        table.row("fmu", f"{o['fmi2_case']} as FMI 3.0 pair ({o['case']}, clocks in Event Mode), switching amplifiers, "
                  f"Rust master, alternating run by run with the FMI 2.0 pair",
                  rate({"median_rtf": o["fmi3_median_rtf"], "us_per_step": o["us_per_step"]}),
                  f"FMI 2.0 pair {float(o['fmi2_median_rtf']):.1f}x ({ir(o['fmi2_case'])})", f"{ratio:.3f} of the FMI 2.0 rate",
                  f">= {FMI3_RATIO:g}: {met(ratio >= FMI3_RATIO)}", spread_rtf(o), ir(o["case"]), (o,))
    for o in every(fmu, "cosim", group="scaling"):
        table.row("scaling", f"{o['case']}: K={o['modes']}, {o['radial']} radial AMB, Rust master", rate(o),
                  spread=spread_rtf(o), instructions=ir(o["case"]), load=(o,))


def overhead_rows(table: Table, fmu, fmpy, profile) -> None:
    calls = {"pair_step": "both doSteps + get/set of one communication step", "exchange": "get/set of one communication step",
             "amb_step": "controller doStep", "rotor_step": "rotor doStep (the remainder)"}
    cases = []
    for _, r in fmu + fmpy:
        if r.get("call") and r["case"] not in cases:
            cases.append(r["case"])
    for case in cases:
        per_call = {call: float(r["ir_per_call"]) for call in calls if (r := find(profile, "profile", case=case, master="rust", call=call))}
        if {"pair_step", "exchange", "amb_step"} <= per_call.keys():
            per_call["rotor_step"] = per_call["pair_step"] - per_call["exchange"] - per_call["amb_step"]
        counts = {call: kilo(v) for call, v in per_call.items()}
        for call, what in calls.items():
            o = find(fmu, "overhead", case=case, call=call)
            rust = f"Rust {float(o['ns_per_call']) / 1e3:.3f} us" if o else "Rust n/a"
            others = every(fmpy, "overhead", case=case, call=call)
            masters = [f"{f['master']} {float(f['ns_per_call']) / 1e3:.2f} us" for f in others]
            table.row("overhead", f"{case}: {what}", rust, ", ".join(masters), instructions=counts.get(call, ""),
                      load=(o, *others[:1]) if call == "pair_step" else (), busy_rows=(o, *others))


def memory_rows(table: Table, fmu) -> None:
    for o in every(fmu, "memory"):
        table.row("memory", f"{o['case']}: resident set of the first pair of instances (libraries' pages included) / of a second pair",
                  f"{int(o['first_pair_kib']) / 1024:.1f} MiB / {int(o['second_pair_kib'])} KiB",
                  f"process baseline {int(o['baseline_kib']) / 1024:.1f} MiB, peak {int(o['peak_kib']) / 1024:.1f} MiB")


def profile_rows(table: Table, profile) -> None:
    for _, p in profile:
        if "call" in p:  # an overhead row's loop: its count stands beside that row
            continue
        if "ir" in p:
            table.row("profile", f"{p['case']}: instructions of one computation (callgrind, ross_cases --once)", "",
                      instructions=kilo(p["ir"]))
            continue
        if p.get("master") != "rust":
            table.row("profile", f"{p['case']} through FMPy ({p['master']}): instructions per communication step "
                      f"({p['steps']} steps, the interpreter included)", "", instructions=kilo(p["ir_per_step"]))
            continue
        parts = f"doSteps of both FMUs {float(p['do_steps']) / 1e3:.1f}k, get/set {float(p['exchange']) / 1e3:.1f}k"
        top = ", ".join(f"{f} {pct}%" for f, pct in (t.rsplit(":", 1) for t in p["top"].split(";")))
        averaged = ", averaged amplifiers" if p["amplifier"] == "averaged" else ""
        table.row("profile", f"{p['case']}{averaged}: instructions per communication step ({p['steps']} steps)",
                  f"{parts}", f"top: {top}", instructions=kilo(p["ir_per_step"]))


# The linear analysis' targets (issue 17), seconds.
ANALYSIS_TARGETS = {
    "rsm-one-speed": ("RSM: linear model and eigenvalues at one speed (3600 rpm), each mode with the inner damping at its own frequency", 20e-3),
    "rsm-one-solve": ("RSM: linear model and eigenvalues at one speed (3600 rpm), one solve", 20e-3),
    "campbell-100-test-stand": ("test stand: damped Campbell diagram, 100 speeds", 1.0),
    "campbell-100-rsm": ("RSM: damped Campbell diagram, 100 speeds", 1.0),
    "map-41x41-test-stand": ("test stand: stability map 41 x 41 (spectral radius per point)", 2.0),
    "sensitivity-200-rsm": ("RSM: sensitivity of every axis (8) at 200 frequencies, 3600 rpm", 100e-3),
}


def analysis_rows(table: Table, analysis, cosim) -> None:
    """The linear analysis (linear/benches/linear.rs), the stability map beside the co-simulated one."""
    for case, (what, target) in ANALYSIS_TARGETS.items():
        o = find(analysis, "analysis", case=case)
        if not o:
            continue
        reference = ratio = ""
        c = find(cosim, "cosim_map") if case.startswith("map-") else None
        if c:
            per_point = float(c["seconds"]) / int(c["points"])
            reference = f"co-simulated map of {c['points']} points ({c['grid']}): {float(c['seconds']):.0f} s, {per_point:.2f} s per point"
            ratio = f"{per_point * 1681 / float(o['median_s']):.0f}x per point"
        table.row("analysis", what, ms(o["median_s"]), reference, ratio, f"< {ms(target)}: {met(float(o['median_s']) < target)}",
                  f"{ms(o['min_s'])} - {ms(o['max_s'])}")


def diagnosis_rows(table: Table, diagnosis) -> None:
    """A diagnosis-database case as a campaign worker runs it, and the feature extraction of its
    recording (bench_diagnosis.py); a machine's row without probes is the reference of its row
    with them."""
    names = {"test-stand": "test stand", "rsm": "RSM"}
    for kind, what in (("case", "one database case (run-in state restored, {s:g} s simulated and recorded, features)"),
                       ("features", "features of a recording ({samples} samples, {channels} channels)")):
        for o in every(diagnosis, kind):
            probes = int(o["probes"])
            figure = (f"{names.get(o['machine'], o['machine'])}, {probes or 'no'} probe{'s' if probes != 1 else ''}: "
                      + what.format(s=float(o.get("simulated_s", "nan")), samples=o.get("samples"), channels=o.get("channels")))
            reference = ratio = ""
            bare = find(diagnosis, kind, machine=o["machine"], probes="0") if probes else None
            if bare:
                reference = f"without probes: {ms(bare['median_s'])}"
                ratio = f"{float(o['median_s']) / float(bare['median_s']):.2f}x"
            table.row("diagnosis", figure, ms(o["median_s"]), reference, ratio, "", spread_s(o), load=(o,))


def readme_table(ours, ross, fmu, fmpy, profile) -> list[str]:
    """The README's speed table (`scripts/bench readme` measures its rows): one figure per row with
    its spread, its instruction count, the peer and the target; a row timed on a busy machine is
    marked. Rows whose figures were not measured in this run are left out."""
    out = ["| what | ours: median (spread of the runs) | instructions | against | target |", "|---|---|---|---|---|"]

    def count(case, master="rust", amplifier="switching", key="ir_per_step"):
        p = find(profile, "profile", case=case, master=master, amplifier=amplifier)
        return kilo(p[key]) if p and key in p else "n/a"

    def mark(*rows):
        return " (**busy machine**)" if any(busy(r) for r in rows) else ""

    cosim = {"test-stand": "test stand", "rsm": "RSM"}
    for name, label in cosim.items():
        for amplifier, targets in (("switching", TARGETS), ("averaged", AVERAGED_TARGETS)):
            o = find(fmu, "cosim", group="fmu", case=name, amplifier=amplifier)
            if not o:
                continue
            rtf = float(o["median_rtf"])
            out.append(f"| {label} at 3600 rpm, {amplifier} amplifiers: both FMUs through fmi2 from a Rust master, 10 kHz | "
                       f"{rtf:.1f}x real time ({spread_rtf(o)}){mark(o)} | {count(name, amplifier=amplifier)} per step | | "
                       f">= {targets[name]:g}x: {met(rtf >= targets[name])} |")
    o = find(fmu, "cosim", group="fmu", case="test-stand", amplifier="switching")
    masters = {f["master"]: f for f in every(fmpy, "cosim", case="test-stand")}
    if o and masters:
        step, ir = float(o["us_per_step"]), find(profile, "profile", case="test-stand", master="rust", amplifier="switching")
        figures, counts, ratios, ok = [], [], [], True
        for m, label in (("fmpy-arrays", "low-level calls on arrays"), ("fmpy", "getReal/setReal on lists")):
            f = masters.get(m)
            if not f:
                continue
            ratio = float(f["us_per_step"]) / step
            ok &= ratio <= TARGETS["fmpy"]
            figures.append(f"{label} {float(f['median_rtf']):.1f}x ({spread_rtf(f)}){mark(f, o)}")
            p = find(profile, "profile", case="test-stand", master=m)
            counts.append(f"{kilo(p['ir_per_step'])}" if p else "n/a")
            by_count = f", {float(p['ir_per_step']) / float(ir['ir_per_step']):.1f}x the instructions" if p and ir else ""
            ratios.append(f"{ratio:.1f}x slower{by_count}")
        out.append(f"| test stand, switching amplifiers, through FMPy | {'; '.join(figures)} | {' / '.join(counts)} per step | "
                   f"the Rust master: {' / '.join(ratios)} | <= 3x: {met(ok)} |")
    for kind, case, what, key in (("modal", {"case": "friswell48"}, "modal basis, Friswell 5.9.1 with 48 elements (K = 14)", "friswell48"),
                                  ("campbell", {"case": "friswell6", "speeds": "100"}, "Campbell diagram, 100 speeds (modal basis included)", "campbell100")):
        o, r = find(ours, kind, **case), find(ross, kind, **case)
        if not o:
            continue
        p = find(profile, "profile", case=key)
        peer = f"ROSS `run_{kind}` {ms(r['median_s'])} ({spread_s(r)}){mark(r)}: {float(r['median_s']) / float(o['median_s']):.0f}x slower" if r else "ROSS n/a"
        target = f">= 20x: {met(float(r['median_s']) / float(o['median_s']) >= TARGETS[kind])}" if r else ""
        out.append(f"| {what} | {ms(o['median_s'])} ({spread_s(o)}){mark(o)} | {kilo(p['ir']) if p else 'n/a'} | {peer} | {target} |")
    o = find(fmu, "linear")
    if o:
        paths = {r["path"]: r for r in every(ross, "linear") if "median_s" in r}
        peers = [f"ROSS {label} {ms(paths[k]['median_s'])}{mark(paths[k])}: {float(paths[k]['median_s']) / float(o['median_s']):.0f}x slower"
                 for k, label in (("pseudomodal", "Newmark, pseudo-modal"), ("default", "lsim")) if k in paths]
        fastest = min((float(r["median_s"]) for r in paths.values()), default=None)
        target = f">= 20x: {met(fastest / float(o['median_s']) >= TARGETS['linear'])}" if fastest else ""
        out.append(f"| linear unbalance response, 1 s at 10 kHz, the rotor FMU through fmi2 (instantiation included) | "
                   f"{ms(o['median_s'])} ({spread_s(o)}){mark(o)} | {count(o['case'])} per step | {'; '.join(peers) or 'ROSS n/a'} | {target} |")
    return out


def main(argv: list[str]) -> int:
    out, machine, version, ross_note, date, fmpy_version, load_note = argv
    out = Path(out)
    ours, ross, fmu, fmpy, profile = (parse(out / n) for n in ("ours.txt", "ross.txt", "fmu.txt", "fmpy.txt", "profile.txt"))
    analysis, cosim_map, diagnosis = (parse(out / n) for n in ("analysis.txt", "analysis_cosim.txt", "diagnosis.txt"))
    ross_version = next((f"ROSS {r['ross']} (numpy {r['numpy']}, Python {r['python']})" for k, r in ross if k == "version"), None)
    lines = [f"machine: {machine}", f"ours:    {version}", f"ROSS:    {ross_version or ross_note}",
             f"FMPy:    {fmpy_version}", f"date:    {date}", f"load:    {load_note}", ""]
    table = Table()
    ross_rows(table, ours, ross, profile)
    linear = linear_rows(table, fmu, ross, profile)
    cosim_rows(table, fmu, fmpy, profile)
    overhead_rows(table, fmu, fmpy, profile)
    memory_rows(table, fmu)
    analysis_rows(table, analysis, cosim_map)
    diagnosis_rows(table, diagnosis)
    profile_rows(table, profile)
    lines += table.lines()
    if table.busy:
        warning = (f"WARNING: {len(table.busy)} rows were timed while the machine was busy (other processes above {BUSY_CORES:g} "
                   f"of a core, or more than {BUSY_STEAL_PCT:g}% of the CPU time stolen): their times are depressed, their "
                   "instruction counts are not. Re-run them on an idle machine: " + "; ".join(table.busy))
        lines += ["", warning]
        print(warning, file=sys.stderr)
    camp = [o for k, o in ours if k == "campbell"]
    if camp:
        lines += ["", "Campbell rows include ModalModel::build; the diagram alone from a built model: "
                  + ", ".join(f"{o['speeds']} speeds {float(o['pencil_median_s']) * 1e3:.3f} ms" for o in camp)]
    lines += linear + frequency_check(table, ours, ross)
    text = "\n".join(lines) + "\n"
    print(text, end="")
    (out / "table.md").write_text(text)
    readme = readme_table(ours, ross, fmu, fmpy, profile)
    (out / "readme.md").write_text(f"{date}, {machine}, {version}; {load_note}\n\n" + "\n".join(readme) + "\n")
    return 1 if table.failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
