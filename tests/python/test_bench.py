"""scripts/bench's machinery, each part against an expectation of its own:

- the load beside each row (rotoramb/machine_load.py, the Python twin of tests/src/load.rs): two
  hand-made /proc/stat readings give the other processes' cores and the stolen share computed by
  hand; live, a child process that burns a known CPU time shows up as other processes' time, and
  this process's own ticks follow its CPU clock;
- the table (rotoramb/bench_table.py) from raw lines written here: each row carries its spread,
  its instruction count and its load, a row measured on a busy machine is marked and named in the
  closing warning, an idle one is not; the README's speed table has the same figures.
"""

import os
import resource
import subprocess
import sys
import time

import pytest

from rotoramb import bench_table
from rotoramb.machine_load import Load

CPUS = "cpu0 1 0 0 0 0 0 0 0 0 0\ncpu1 1 0 0 0 0 0 0 0 0 0\n"


def self_stat(utime: int, stime: int) -> str:
    return f"4242 (bench (py)) R 1 4242 4242 0 -1 4194304 100 0 0 0 {utime} {stime} 0 0 20 0 1 0 100 1000 100"


def test_others_and_steal_from_two_readings():
    # Over 200 ticks of 2 CPUs: 60 user, 10 nice, 20 system, 95 idle, 5 iowait, 10 steal; busy
    # without steal 90, this process 50 of it: the others 40 ticks of 100 per CPU = 0.4 cores.
    a = Load(f"cpu  1000 100 500 8000 50 0 0 30 0 0\n{CPUS}", self_stat(300, 20))
    b = Load(f"cpu  1060 110 520 8095 55 0 0 40 0 0\n{CPUS}", self_stat(340, 30))
    assert a.fields_to(b, "1.25") == "others=0.40 steal=5.0 load1=1.25"
    assert Load("", "").fields_to(Load("", ""), "nan") == "others=nan steal=nan load1=nan"


def _fields(text: str) -> dict[str, float]:
    return {k: float(v) for k, v in (f.split("=") for f in text.split())}


def test_a_busy_child_counts_as_other_processes():
    """A child that burns 0.4 s of CPU: the other processes' core-seconds over the interval are at
    least 80 % of the child's CPU time (the kernel's tick sampling), whatever else runs."""
    burn = "import time\nt = time.process_time()\nwhile time.process_time() - t < 0.4:\n    pass\n"
    load, t0 = Load(), time.monotonic()
    child = subprocess.Popen([sys.executable, "-c", burn])
    _, status, usage = os.wait4(child.pid, 0)
    child.returncode = os.waitstatus_to_exitcode(status)
    elapsed = time.monotonic() - t0
    f = _fields(load.fields())
    assert child.returncode == 0
    child_cpu = usage.ru_utime + usage.ru_stime
    assert child_cpu >= 0.4
    assert f["others"] * elapsed >= 0.8 * child_cpu, (f, elapsed, child_cpu)


def test_own_ticks_follow_this_process_cpu_clock():
    tick = 1 / os.sysconf("SC_CLK_TCK")
    a, c0 = Load(), resource.getrusage(resource.RUSAGE_SELF)
    t = time.process_time()
    while time.process_time() - t < 0.3:
        pass
    b, c1 = Load(), resource.getrusage(resource.RUSAGE_SELF)
    cpu = (c1.ru_utime + c1.ru_stime) - (c0.ru_utime + c0.ru_stime)
    assert (b.own - a.own) * tick == pytest.approx(cpu, abs=3 * tick)


LOAD_IDLE = "others=0.02 steal=0.0 load1=0.31"
LOAD_BUSY = "others=0.85 steal=0.4 load1=1.97"
FMU = [
    "cosim case=test-stand group=fmu amplifier=switching modes=8 radial=2 seconds=1 runs=40 median_rtf=80.0 min_rtf=70.0 "
    f"max_rtf=85.0 us_per_step=1.25 touchdowns=0 {LOAD_IDLE}",
    "cosim case=test-stand group=fmu amplifier=averaged modes=8 radial=2 seconds=1 runs=40 median_rtf=50.0 min_rtf=31.5 "
    f"max_rtf=88.0 us_per_step=2.0 touchdowns=0 {LOAD_BUSY}",
]
FMPY = [f"cosim master=fmpy-arrays case=test-stand group=fmu seconds=1 runs=5 median_rtf=15.0 min_rtf=14.0 max_rtf=16.0 "
        f"us_per_step=6.6667 {LOAD_IDLE}"]
PROFILE = [
    "profile case=test-stand master=rust amplifier=switching steps=1000 ir_per_step=16234 exchange=1600 do_steps=14600 "
    "top=step::step:27.0;coils::advance_clocked:25.0",
    "profile case=test-stand master=rust amplifier=averaged steps=1000 ir_per_step=12010 exchange=1600 do_steps=10400 "
    "top=step::step:35.0",
    "profile case=test-stand master=fmpy-arrays amplifier=switching steps=1000 ir_per_step=61500",
]


def test_table_shows_spread_instructions_and_load_and_warns_about_busy_rows(tmp_path, capsys):
    for name, lines in (("fmu.txt", FMU), ("fmpy.txt", FMPY), ("profile.txt", PROFILE)):
        (tmp_path / name).write_text("\n".join(lines) + "\n")
    code = bench_table.main([str(tmp_path), "2 cores, AMD EPYC", "rotor-model 0.1.0", "unavailable: not run", "2026-12-21 15:00 UTC",
                             "FMPy 0.3.32", "load average 0.3 at the start"])
    assert code == 0
    text = (tmp_path / "table.md").read_text()
    rows = {line.split(" | ")[1]: line for line in text.splitlines() if line.startswith("| fmu |")}
    switching = next(r for f, r in rows.items() if f.startswith("test-stand, full fidelity"))
    averaged = next(r for f, r in rows.items() if f.startswith("test-stand, averaged"))
    fmpy = next(r for f, r in rows.items() if "through FMPy" in f)
    assert "80.0x real time" in switching and "70.0x - 85.0x" in switching and "16.2k per step" in switching
    assert "others 0.02 cores, steal 0.0%, load 0.31" in switching and "busy" not in switching
    assert "50.0x real time" in averaged and "31.5x - 88.0x" in averaged and "12.0k per step" in averaged
    assert "**busy**: others 0.85 cores" in averaged
    assert "61.5k per step" in fmpy and "5.3x slower" in fmpy  # 6.6667 us against 1.25 us
    assert "machine: 2 cores, AMD EPYC" in text and "load:    load average 0.3 at the start" in text
    warning = next(line for line in text.splitlines() if line.startswith("WARNING"))
    assert warning.startswith("WARNING: 1 rows were timed while the machine was busy")
    assert "test-stand, averaged amplifiers" in warning and "full fidelity" not in warning
    assert "WARNING: 1 rows" in capsys.readouterr().err
    # The README's speed table: the rows measured here, the busy one marked.
    readme = (tmp_path / "readme.md").read_text().splitlines()
    assert readme[0] == "2026-12-21 15:00 UTC, 2 cores, AMD EPYC, rotor-model 0.1.0; load average 0.3 at the start"
    rows = [r for r in readme if r.startswith("| test stand")]
    assert len(rows) == 3
    assert "80.0x real time (70.0x - 85.0x) | 16.2k per step | | >= 50x: met |" in rows[0]
    assert "50.0x real time (31.5x - 88.0x) (**busy machine**) | 12.0k per step | | >= 100x: **not met** |" in rows[1]
    assert "low-level calls on arrays 15.0x (14.0x - 16.0x)" in rows[2] and "5.3x slower, 3.8x the instructions" in rows[2]


OVERHEAD = [f"overhead case=test-stand call={call} runs=5 calls=20000 ns_per_call={ns} {LOAD_IDLE}"
            for call, ns in (("pair_step", 2822.0), ("exchange", 182.0), ("amb_step", 76.0), ("rotor_step", 2564.0))]
OVERHEAD_PROFILE = [f"profile case=test-stand master=rust call={call} calls=2000 ir_per_call={ir}"
                    for call, ir in (("pair_step", 16900), ("exchange", 2000), ("amb_step", 700))]


def test_every_overhead_row_has_its_instruction_count_the_rotor_step_the_remainder(tmp_path):
    (tmp_path / "fmu.txt").write_text("\n".join(OVERHEAD) + "\n")
    (tmp_path / "profile.txt").write_text("\n".join(OVERHEAD_PROFILE) + "\n")
    code = bench_table.main([str(tmp_path), "2 cores, AMD EPYC", "rotor-model 0.1.0", "unavailable: not run", "2026-12-21 15:00 UTC",
                             "FMPy 0.3.32", "load average 0.3 at the start"])
    assert code == 0
    rows = {line.split(" | ")[1]: line.split(" | ") for line in (tmp_path / "table.md").read_text().splitlines() if line.startswith("| overhead |")}
    counts = {figure.split(": ", 1)[1]: cells[4] for figure, cells in rows.items()}
    assert counts == {"both doSteps + get/set of one communication step": "16.9k", "get/set of one communication step": "2.0k",
                      "controller doStep": "0.7k", "rotor doStep (the remainder)": "14.2k"}, counts
    assert "Rust 2.822 us" in rows["test-stand: both doSteps + get/set of one communication step"][2]


DIAGNOSIS = [
    f"case machine=rsm probes=2 median_s=0.45 min_s=0.44 max_s=0.5 runs=5 simulated_s=1 {LOAD_IDLE}",
    f"features machine=rsm probes=2 median_s=0.09 min_s=0.08 max_s=0.1 runs=5 samples=6000 channels=49 {LOAD_IDLE}",
    f"case machine=rsm probes=0 median_s=0.3 min_s=0.29 max_s=0.31 runs=5 simulated_s=1 {LOAD_IDLE}",
    f"features machine=rsm probes=0 median_s=0.06 min_s=0.05 max_s=0.07 runs=5 samples=6000 channels=49 {LOAD_IDLE}",
]


def test_diagnosis_rows_compare_each_machine_with_and_without_its_probes(tmp_path):
    (tmp_path / "diagnosis.txt").write_text("\n".join(DIAGNOSIS) + "\n")
    assert bench_table.main([str(tmp_path), "2 cores", "rotor-model 0.1.0", "unavailable: not run", "2026-12-24 16:00 UTC",
                             "FMPy 0.3.32", "load average 0.1"]) == 0
    rows = [line for line in (tmp_path / "table.md").read_text().splitlines() if line.startswith("| diagnosis |")]
    assert len(rows) == 4
    case = next(r for r in rows if r.startswith("| diagnosis | RSM, 2 probes: one database case (run-in state restored, 1 s simulated"))
    assert "| 450 ms | 440 ms - 500 ms |" in case and "without probes: 300 ms | 1.50x |" in case
    features = next(r for r in rows if "2 probes: features of a recording (6000 samples, 49 channels)" in r)
    assert "| 90 ms |" in features and "without probes: 60 ms | 1.50x |" in features
    bare = next(r for r in rows if r.startswith("| diagnosis | RSM, no probes: features"))
    assert "without probes" not in bare
