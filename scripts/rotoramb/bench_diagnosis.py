"""The diagnosis rows of scripts/bench: what one database case costs a campaign worker, and the
feature extraction of one recording (`features.extract`, the same code for the database and for
`scripts/diagnose`), on the diagnosis databases' machines and probes
(examples/campaigns/{test-stand,rsm}-db.toml, healthy, 3300 rpm, no side load). Writes one line
per row:

    case machine=<m> probes=<n> median_s=<s> min_s=<s> max_s=<s> runs=<n> simulated_s=<s> <load>
    features machine=<m> probes=<n> median_s=<s> min_s=<s> max_s=<s> runs=<n> samples=<N> channels=<M> <load>

`case`: a branched case as the campaign runs it (tasks.run_case: the FMUs loaded, the run-in's
FMU states restored, the case's `duration` simulated and recorded, its features extracted);
`features`: the extraction alone, from that case's recording. Each row with the database's
probes and without them (probes=0). Each figure is the median of at least five runs, and of
at least a second of them, after a warm-up. (<load>: others=<cores> steal=<%> load1=<x>, machine_load.py.)

    .venv/bin/python scripts/rotoramb/bench_diagnosis.py
"""

from __future__ import annotations

import math
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from machine_load import Load  # noqa: E402  scripts/rotoramb/, this script's folder
from rotoramb import features as feats  # noqa: E402
from rotoramb import fmus as fmu_build  # noqa: E402
from rotoramb.campaign import tasks  # noqa: E402
from rotoramb.campaign.spec import expand, load_spec  # noqa: E402
from rotoramb.fmus import ROOT  # noqa: E402
from rotoramb.scenarios.common import Machine  # noqa: E402

SPECS = {"test-stand": ROOT / "examples/campaigns/test-stand-db.toml", "rsm": ROOT / "examples/campaigns/rsm-db.toml"}
SPEED_RPM = 3300.0
RUNS = 5
MIN_WINDOW_S = 1.0
"""The timed runs of a row last at least this long: its load reading then spans 100 clock ticks."""


def healthy_case(spec_path: Path, with_probes: bool):
    """The spec's healthy case at SPEED_RPM without side load, its FMUs, its machine file and the
    probes."""
    spec = load_spec(spec_path)
    parameters = dict(spec.settings.parameters)
    if not with_probes:
        parameters = {k: (0.0 if k.endswith(".probe.amplitude") else v) for k, v in parameters.items()}
    spec = replace(spec, settings=replace(spec.settings, parameters=parameters), speeds_rpm=(SPEED_RPM,),
                   inputs={k: (0.0,) for k in spec.inputs}, faults=())
    fm = fmu_build.export_fmus(spec.machine)
    fmus = (fm.rotor, fm.amb)
    case = expand(spec, fmus).cases[0]
    return case, fmus, spec.machine, feats.probes_of(parameters)


def timed(action) -> tuple[list[float], str]:
    """The wall times of the calls after a warm-up, at least RUNS and at least MIN_WINDOW_S in
    all (the load reading counts clock ticks of 10 ms), and the machine's load over them."""
    t0 = time.perf_counter()
    action()
    runs = max(RUNS, math.ceil(MIN_WINDOW_S / max(time.perf_counter() - t0, 1e-6)))
    start = Load()
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        action()
        times.append(time.perf_counter() - t0)
    return times, start.fields()


def stats(times: list[float]) -> str:
    return (f"median_s={statistics.median(times):.6g} min_s={min(times):.6g} max_s={max(times):.6g} runs={len(times)}")


def main() -> int:
    for machine, spec_path in SPECS.items():
        for with_probes in (True, False):
            case, fmus, machine_file, probes = healthy_case(spec_path, with_probes)
            machine_text = machine_file.read_text()
            start = tasks.run_in(case.group, fmus)
            times, load = timed(lambda: tasks.run_case(case, start, fmus, machine_text))
            print(f"case machine={machine} probes={len(probes)} {stats(times)} simulated_s={case.n_case * case.group.step:g} {load}", flush=True)
            recording = tasks.run_case(case, start, fmus, machine_text, keep_recording=True)["recording"]
            t = recording.pop("time")
            retainers = feats.nearest_retainers(Machine(machine_file))
            times, load = timed(lambda: feats.extract(t, recording, retainers, probes))
            print(f"features machine={machine} probes={len(probes)} {stats(times)} samples={len(t)} channels={len(recording)} {load}",
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
