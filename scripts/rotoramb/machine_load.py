"""What else the machine did while a benchmark row was timed (Linux /proc), as tests/src/load.rs
does for the Rust benches: the CPU time of the other processes (in cores) and the stolen share of
all CPU time, from /proc/stat at the row's start and end, and the 1-minute load average at its
end. The benches print `Load.fields()` beside each timed figure:

    load = Load()
    ... timed runs ...
    print(f"... {load.fields()}")      # others=<cores> steal=<%> load1=<x>

No imports beyond the standard library: bench_ross.py runs it in ROSS's own virtualenv.
"""

from __future__ import annotations


def _read(path: str) -> str:
    try:
        with open(path) as f:
            return f.read()
    except OSError:
        return ""


def cpu_ticks(proc_stat: str) -> tuple[int, int, int, int] | None:
    """From /proc/stat's text: (busy without steal, steal, total) over all CPUs in clock ticks,
    and the number of CPUs (user nice system idle iowait irq softirq steal; guest time is in user)."""
    lines = proc_stat.splitlines()
    line = next((l for l in lines if l.startswith("cpu ")), None)
    if line is None:
        return None
    cores = sum(1 for l in lines if l.startswith("cpu") and l[3:4].isdigit())
    v = [int(x) for x in line.split()[1:9]]
    if len(v) < 8:
        return None
    idle, iowait, steal = v[3], v[4], v[7]
    total = sum(v)
    return total - idle - iowait - steal, steal, total, cores


def own_ticks(self_stat: str) -> int | None:
    """utime + stime (all threads) from /proc/self/stat's text, in clock ticks."""
    if ")" not in self_stat:
        return None
    rest = self_stat[self_stat.rfind(")") + 1:].split()
    return int(rest[11]) + int(rest[12])


def load_average() -> str:
    text = _read("/proc/loadavg").split()
    return text[0] if text else "nan"


class Load:
    """A reading of the counters (now, or from given /proc texts); `fields()` compares it with now."""

    def __init__(self, proc_stat: str | None = None, self_stat: str | None = None):
        self.cpu = cpu_ticks(_read("/proc/stat") if proc_stat is None else proc_stat)
        self.own = own_ticks(_read("/proc/self/stat") if self_stat is None else self_stat)

    def fields(self) -> str:
        return self.fields_to(Load(), load_average())

    def fields_to(self, end: "Load", load1: str) -> str:
        """others=<cores> steal=<%> load1=<x> from this reading to `end` (nan where /proc could not be read)."""
        others = steal = "nan"
        if None not in (self.cpu, end.cpu, self.own, end.own) and end.cpu[2] > self.cpu[2]:
            total = end.cpu[2] - self.cpu[2]
            per_core = total / max(end.cpu[3], 1)
            others = f"{max(0, (end.cpu[0] - self.cpu[0]) - (end.own - self.own)) / per_core:.2f}"
            steal = f"{100 * (end.cpu[1] - self.cpu[1]) / total:.1f}"
        return f"others={others} steal={steal} load1={load1}"
