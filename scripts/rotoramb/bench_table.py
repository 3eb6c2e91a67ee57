"""The table of scripts/bench: reads the raw lines the benches wrote into out/bench/ (ours.txt from
rotor-model/benches/ross_cases.rs, ross.txt from bench_ross.py, fmu.txt from
tests/benches/fmu_suite.rs, fmpy.txt from bench_fmpy.py, profile.txt from bench_profile.py), prints one markdown table with a header
(machine, versions, date) and the checks, writes it to out/bench/table.md, and exits non-zero when
a check fails (natural frequencies against ROSS, linear response amplitudes against ROSS).

    python3 scripts/rotoramb/bench_table.py <out dir> <machine> <ours version> <ROSS note> <date> <FMPy version>
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

FREQUENCY_TOLERANCE = 1e-3
# The linear response's 1x amplitudes and phases at both disks, ours against ROSS (docs/benchmarks.md):
# "same modes" are ROSS's Newmark on the pseudo-modal basis with our 14 modes per plane and the exact
# steady state of that reduced model; "full" are ROSS's lsim and steady state of the 294-dof model,
# which add the truncation to 14 of 98 modes per plane (3e-3 here). Both integrators are second order
# in the step: ours at the FMU's default internal step (100 us) is measured 6.5e-3 off the exact
# reduced steady state, at 1e-5 s 5e-5 (the h^2 law from 6.5e-3); ROSS's trapezoidal rule at 1e-4 s,
# 5e-4 in amplitude and 1e-3 rad in phase. So the fine run (1e-5 s) checks that the two codes
# integrate the same model, the default run the error a user gets at the default step.
TOLERANCES = {  # (amplitude relative, phase rad) per (our run, ROSS path)
    ("fine", "steady_reduced"): (1e-3, 1e-3),
    ("fine", "pseudomodal"): (2e-3, 3e-3),
    ("fine", "steady_full"): (5e-3, 5e-3),
    ("fine", "default"): (5e-3, 5e-3),
    ("default", "steady_reduced"): (1e-2, 1e-2),
    ("default", "pseudomodal"): (1e-2, 1e-2),
    ("default", "steady_full"): (1.5e-2, 1.5e-2),
    ("default", "default"): (1.5e-2, 1.5e-2),
}
TARGETS = {"modal": 20.0, "campbell": 20.0, "linear": 20.0, "test-stand": 50.0, "rsm": 10.0, "fmpy": 3.0}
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
    return f"{float(seconds) * 1e3:.3g} ms"


def met(ok: bool) -> str:
    return "met" if ok else "**not met**"


class Table:
    """Rows of | group | figure | ours | reference | ratio | target |."""

    def __init__(self):
        self.rows: list[str] = []
        self.notes: list[str] = []
        self.failed = False

    def row(self, group, figure, ours, reference="", ratio="", target=""):
        self.rows.append(f"| {group} | {figure} | {ours} | {reference} | {ratio} | {target} |")

    def lines(self) -> list[str]:
        head = ["| group | figure | ours | reference | ratio | target |", "|---|---|---:|---:|---:|---|"]
        return head + self.rows


def ross_rows(table: Table, ours, ross) -> None:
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
        if r:
            ratio = float(r["median_s"]) / float(o["median_s"])
            table.row(group, figure, ms(o["median_s"]), f"ROSS {ms(r['median_s'])}", f"{ratio:.0f}x",
                      f">= 20x: {met(ratio >= TARGETS[group])}")
        else:
            table.row(group, figure, ms(o["median_s"]), "ROSS n/a")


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


def linear_rows(table: Table, fmu, ross) -> list[str]:
    o = find(fmu, "linear")
    if not o:
        return []
    paths = {r["path"]: r for r in every(ross, "linear")}
    timed = {p: r for p, r in paths.items() if "median_s" in r}
    fastest = min(timed.values(), key=lambda r: float(r["median_s"]), default=None)
    label = {"default": "run_time_response default (lsim, full model)", "pseudomodal": "run_time_response Newmark + pseudo-modal"}
    for path, r in timed.items():
        ratio = float(r["median_s"]) / float(o["median_s"])
        target = f">= 20x (fastest ROSS path): {met(ratio >= TARGETS['linear'])}" if r is fastest else ""
        table.row("linear", f"unbalance response 1 s at 10 kHz, friswell48, rotor FMU (fmi2, K={o['modes']}) vs {label[path]} ({r['modes']} modes)",
                  ms(o["median_s"]), f"ROSS {ms(r['median_s'])}", f"{ratio:.0f}x", target)
    if not timed:
        table.row("linear", f"unbalance response 1 s at 10 kHz, friswell48, rotor FMU (fmi2, K={o['modes']})", ms(o["median_s"]), "ROSS n/a")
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


def cosim_rows(table: Table, fmu, fmpy) -> None:
    for o in every(fmu, "cosim", group="fmu", amplifier="averaged"):
        rtf, step, name = float(o["median_rtf"]), float(o["us_per_step"]), o["case"]
        target = AVERAGED_TARGETS.get(name)
        table.row("fmu", f"{name}, averaged amplifiers (K={o['modes']}, {o['radial']} radial AMB, retainers), Rust master (fmi crate)",
                  f"{rtf:.1f}x real time, {step:.2f} us/step", "", "",
                  f">= {target:g}x: {met(rtf >= target)}" if target else "")
    for o in every(fmu, "cosim", group="fmu", amplifier="switching"):
        rtf, step = float(o["median_rtf"]), float(o["us_per_step"])
        name = o["case"]
        target = TARGETS.get(name)
        table.row("fmu", f"{name}, full fidelity (K={o['modes']}, {o['radial']} radial AMB, switching amplifiers, retainers), Rust master (fmi crate)",
                  f"{rtf:.1f}x real time, {step:.2f} us/step", "", "",
                  f">= {target:g}x: {met(rtf >= target)}" if target else "")
        for f in every(fmpy, "cosim", case=name):
            ratio = float(f["us_per_step"]) / step
            table.row("fmu", f"{name}, the same through FMPy ({f['master']})", f"{float(f['median_rtf']):.1f}x real time, {float(f['us_per_step']):.2f} us/step",
                      "Rust master", f"{ratio:.1f}x slower", f"<= 3x: {met(ratio <= TARGETS['fmpy'])}")
    for o in every(fmu, "cosim", group="scaling"):
        table.row("scaling", f"{o['case']}: K={o['modes']}, {o['radial']} radial AMB, Rust master",
                  f"{float(o['median_rtf']):.1f}x real time, {float(o['us_per_step']):.2f} us/step")


def overhead_rows(table: Table, fmu, fmpy) -> None:
    calls = {"pair_step": "both doSteps + get/set of one communication step", "exchange": "get/set of one communication step",
             "amb_step": "controller doStep", "rotor_step": "rotor doStep (the remainder)"}
    cases = []
    for _, r in fmu + fmpy:
        if r.get("call") and r["case"] not in cases:
            cases.append(r["case"])
    for case in cases:
        for call, what in calls.items():
            o = find(fmu, "overhead", case=case, call=call)
            rust = f"Rust {float(o['ns_per_call']) / 1e3:.3f} us" if o else "Rust n/a"
            masters = [f"{f['master']} {float(f['ns_per_call']) / 1e3:.2f} us" for f in every(fmpy, "overhead", case=case, call=call)]
            table.row("overhead", f"{case}: {what}", rust, ", ".join(masters))


def memory_rows(table: Table, fmu) -> None:
    for o in every(fmu, "memory"):
        table.row("memory", f"{o['case']}: resident set of the first pair of instances (libraries' pages included) / of a second pair",
                  f"{int(o['first_pair_kib']) / 1024:.1f} MiB / {int(o['second_pair_kib'])} KiB",
                  f"process baseline {int(o['baseline_kib']) / 1024:.1f} MiB, peak {int(o['peak_kib']) / 1024:.1f} MiB")


def profile_rows(table: Table, profile) -> None:
    for _, p in profile:
        parts = f"doSteps of both FMUs {float(p['do_steps']) / 1e3:.1f}k, get/set {float(p['exchange']) / 1e3:.1f}k"
        top = ", ".join(f"{f} {pct}%" for f, pct in (t.rsplit(":", 1) for t in p["top"].split(";")))
        table.row("profile", f"{p['case']}: instructions per communication step (callgrind, {p['steps']} steps)",
                  f"{float(p['ir_per_step']) / 1e3:.1f}k ({parts})", f"top: {top}")


def main(argv: list[str]) -> int:
    out, machine, version, ross_note, date, fmpy_version = argv
    out = Path(out)
    ours, ross, fmu, fmpy, profile = (parse(out / n) for n in ("ours.txt", "ross.txt", "fmu.txt", "fmpy.txt", "profile.txt"))
    ross_version = next((f"ROSS {r['ross']} (numpy {r['numpy']}, Python {r['python']})" for k, r in ross if k == "version"), None)
    lines = [f"machine: {machine}", f"ours:    {version}", f"ROSS:    {ross_version or ross_note}",
             f"FMPy:    {fmpy_version}", f"date:    {date}", ""]
    table = Table()
    ross_rows(table, ours, ross)
    linear = linear_rows(table, fmu, ross)
    cosim_rows(table, fmu, fmpy)
    overhead_rows(table, fmu, fmpy)
    memory_rows(table, fmu)
    profile_rows(table, profile)
    lines += table.lines()
    camp = [o for k, o in ours if k == "campbell"]
    if camp:
        lines += ["", "Campbell rows include ModalModel::build; the diagram alone from a built model: "
                  + ", ".join(f"{o['speeds']} speeds {float(o['pencil_median_s']) * 1e3:.3f} ms" for o in camp)]
    lines += linear + frequency_check(table, ours, ross)
    text = "\n".join(lines) + "\n"
    print(text, end="")
    (out / "table.md").write_text(text)
    return 1 if table.failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
