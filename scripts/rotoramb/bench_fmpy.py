"""The FMPy side of scripts/bench's FMU rows: the same cases as tests/benches/fmu_suite.rs (read
from out/bench/cases.txt, which bench_fmus.py writes), co-simulated by a minimal fixed-step
master on FMPy's FMU2Slave, as a Python user drives the FMUs. Prints the same lines as the Rust
bench with `master=fmpy`:

    cosim case=<c> group=<g> seconds=<s> runs=<n> median_rtf=<x> min_rtf=<x> max_rtf=<x> us_per_step=<t> <load>
    overhead case=<c> call=<pair_step|exchange|amb_step|rotor_step> runs=<n> ns_per_call=<t> <load>

(<load>: others=<cores> steal=<%> load1=<x>, machine_load.py.)

    .venv/bin/python scripts/rotoramb/bench_fmpy.py [group or case ...]   (groups: fmu, overhead)
    .venv/bin/python scripts/rotoramb/bench_fmpy.py --steps <fmpy|fmpy-arrays> <case> <n>   (for callgrind)

Each figure is the median of five runs after a warm-up.
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from fmpy import extract, read_model_description
from machine_load import Load  # scripts/rotoramb/, this script's folder
from fmpy.fmi2 import FMU2Slave, fmi2Real, fmi2True, fmi2ValueReference

ROOT = Path(__file__).resolve().parents[2]
H = 1e-4
RUNS = 5


def read_cases(path: Path) -> list[dict[str, str]]:
    return [dict(f.split("=", 1) for f in line.split()) for line in path.read_text().splitlines() if line.strip()]


class Unit:
    """One FMU unpacked once, with its variables by name."""

    def __init__(self, path: str, tmp: str, key: str):
        self.md = read_model_description(path)
        self.dir = extract(path, unzipdir=str(Path(tmp) / key))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.key = key

    def names(self, causality: str) -> list[str]:
        return [v.name for v in self.md.modelVariables if v.causality == causality and v.type == "Real"]

    def start(self, reals: dict[str, float] | None = None, flags: dict[str, bool] | None = None) -> FMU2Slave:
        slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                          modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=self.key)
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        for name, value in (flags or {}).items():
            slave.setBoolean([self.vars[name].valueReference], [value])
        for name, value in (reals or {}).items():
            slave.setReal([self.vars[name].valueReference], [value])
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        return slave


def connections(source: Unit, target: Unit) -> tuple[list[int], list[int]]:
    outputs = set(source.names("output"))
    shared = [n for n in target.names("input") if n in outputs]
    return [source.vars[n].valueReference for n in shared], [target.vars[n].valueReference for n in shared]


class Pair:
    """The rotor and controller FMUs coupled by name, stepped in a Jacobi scheme at H, through
    FMPy's high-level calls (getReal and setReal on lists: new ctypes arrays at every call)."""

    master = "fmpy"

    def __init__(self, rotor: Unit, amb: Unit, reals=None, flags=None):
        self.rotor, self.amb = rotor.start(reals, flags), amb.start()
        self.rotor_out, self.amb_in = connections(rotor, amb)
        self.amb_out, self.rotor_in = connections(amb, rotor)
        self.steps = 0

    def exchange(self) -> None:
        self.amb.setReal(self.amb_in, self.rotor.getReal(self.rotor_out))
        self.rotor.setReal(self.rotor_in, self.amb.getReal(self.amb_out))

    def step_amb(self) -> None:
        self.amb.doStep(self.steps * H, H)

    def step(self) -> None:
        self.exchange()
        t = self.steps * H
        self.rotor.doStep(t, H)
        self.amb.doStep(t, H)
        self.steps += 1

    def free(self) -> None:
        for s in (self.rotor, self.amb):
            s.terminate()
            s.freeInstance()


class ArrayPair(Pair):
    """The same through FMPy's low-level fmi2GetReal / fmi2SetReal / fmi2DoStep with ctypes arrays
    made once: each output array is the input array of the other FMU, so nothing is copied in
    Python."""

    master = "fmpy-arrays"

    def __init__(self, rotor: Unit, amb: Unit, reals=None, flags=None):
        super().__init__(rotor, amb, reals, flags)
        self.vr_rotor_out, self.vr_amb_in, self.vr_amb_out, self.vr_rotor_in = (
            (fmi2ValueReference * len(v))(*v) for v in (self.rotor_out, self.amb_in, self.amb_out, self.rotor_in))
        self.to_amb = (fmi2Real * len(self.rotor_out))()
        self.to_rotor = (fmi2Real * len(self.amb_out))()
        self.n_to_amb, self.n_to_rotor = len(self.rotor_out), len(self.amb_out)

    def exchange(self) -> None:
        r, a = self.rotor, self.amb
        r.fmi2GetReal(r.component, self.vr_rotor_out, self.n_to_amb, self.to_amb)
        a.fmi2SetReal(a.component, self.vr_amb_in, self.n_to_amb, self.to_amb)
        a.fmi2GetReal(a.component, self.vr_amb_out, self.n_to_rotor, self.to_rotor)
        r.fmi2SetReal(r.component, self.vr_rotor_in, self.n_to_rotor, self.to_rotor)

    def step_amb(self) -> None:
        self.amb.fmi2DoStep(self.amb.component, self.steps * H, H, fmi2True)

    def step(self) -> None:
        self.exchange()
        t = self.steps * H
        self.rotor.fmi2DoStep(self.rotor.component, t, H, fmi2True)
        self.amb.fmi2DoStep(self.amb.component, t, H, fmi2True)
        self.steps += 1


def cosim_row(kind: type[Pair], case: dict[str, str], rotor: Unit, amb: Unit, seconds: float) -> None:
    n = round(seconds / H)
    walls = []
    load = None
    for run in range(RUNS + 1):
        pair = kind(rotor, amb, reals={"spin.initial_speed": float(case["rated"])})
        steps = n // 5 if run == 0 else n
        if run == 1:
            load = Load()
        start = time.perf_counter()
        for _ in range(steps):
            pair.step()
        if run > 0:
            walls.append(time.perf_counter() - start)
        pair.free()
    wall = statistics.median(walls)
    print(f"cosim master={kind.master} case={case['case']} group={case['group']} seconds={seconds:g} runs={RUNS} "
          f"median_rtf={seconds / wall:.4f} min_rtf={seconds / max(walls):.4f} max_rtf={seconds / min(walls):.4f} "
          f"us_per_step={wall / n * 1e6:.4f} {load.fields()}", flush=True)


def profiled_steps(kind: type[Pair], case: dict[str, str], rotor: Unit, amb: Unit, steps: int) -> None:
    """For callgrind (bench_profile.py): `steps` communication steps of the case's row between two
    calls of os.getppid (libc's getppid, called nowhere else here), before which the profile dumps
    its counts (--dump-before=getppid): the second dump holds the steps alone, the Python
    interpreter's work included."""
    pair = kind(rotor, amb, reals={"spin.initial_speed": float(case["rated"])})
    os.getppid()
    for _ in range(steps):
        pair.step()
    os.getppid()
    pair.free()


def per_call(calls: int, f) -> float:
    times = []
    for run in range(RUNS + 1):
        start = time.perf_counter()
        for _ in range(calls):
            f()
        if run > 0:
            times.append((time.perf_counter() - start) / calls * 1e9)
    return statistics.median(times)


def linear_flags(rotor: Unit) -> tuple[dict[str, float], dict[str, bool]]:
    bearings = [n[: -len(".linear")] for n in rotor.vars if n.endswith(".linear")]
    return {f"{b}.d_linear": 0.0 for b in bearings}, {f"{b}.linear": True for b in bearings}


def overhead_rows(kind: type[Pair], case: dict[str, str], rotor: Unit, amb: Unit, linear: bool) -> None:
    reals, flags = linear_flags(rotor) if linear else ({}, {})
    pair = kind(rotor, amb, reals, flags)
    calls = 20_000
    load = Load()
    step = per_call(calls, pair.step)

    def amb_alone():
        pair.step_amb()
        pair.steps += 1

    exchange = per_call(calls, pair.exchange)
    amb_step = per_call(calls, amb_alone)
    fields = load.fields()
    for call, ns in (("pair_step", step), ("exchange", exchange), ("amb_step", amb_step),
                     ("rotor_step", step - exchange - amb_step)):
        print(f"overhead master={kind.master} case={case['case']} call={call} runs={RUNS} calls={calls} ns_per_call={ns:.1f} {fields}",
              flush=True)
    pair.free()


def main(argv: list[str]) -> None:
    cases = read_cases(ROOT / "out" / "bench" / "cases.txt")
    if argv[:1] == ["--steps"]:
        master, name, steps = argv[1:4]
        kind = {k.master: k for k in (Pair, ArrayPair)}[master]
        case = next(c for c in cases if c["case"] == name)
        with tempfile.TemporaryDirectory(prefix="bench-fmpy-") as tmp:
            profiled_steps(kind, case, Unit(case["rotor"], tmp, name + "-rotor"), Unit(case["amb"], tmp, name + "-amb"), int(steps))
        return
    filters = [a for a in argv if not a.startswith("--")]

    def wanted(group: str, case: dict[str, str]) -> bool:
        return not filters or any(f == group or f in case["case"] for f in filters)

    with tempfile.TemporaryDirectory(prefix="bench-fmpy-") as tmp:
        units = {}

        def unpacked(case):
            if case["case"] not in units:
                units[case["case"]] = (Unit(case["rotor"], tmp, case["case"] + "-rotor"), Unit(case["amb"], tmp, case["case"] + "-amb"))
            return units[case["case"]]

        for kind in (Pair, ArrayPair):
            for case in cases:
                if case["group"] == "fmu" and wanted("fmu", case):
                    cosim_row(kind, case, *unpacked(case), 1.0)
            for case in cases:
                if case["group"] in ("fmu", "overhead") and wanted("overhead", case):
                    overhead_rows(kind, case, *unpacked(case), linear=case["group"] == "overhead")


if __name__ == "__main__":
    main(sys.argv[1:])
