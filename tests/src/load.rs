//! What else the machine did while a benchmark row was timed (Linux `/proc`): the CPU time of the
//! other processes and the time the hypervisor stole, from `/proc/stat` at the row's start and
//! end, and the 1-minute load average at its end. A benchmark prints `Load::fields` beside each
//! timed figure; `scripts/rotoramb/bench_table.py` shows them and warns about busy rows.
//! (Shared by the benches by `#[path]`: `tests/benches/fmu_suite.rs`, `rotor-model/benches/ross_cases.rs`;
//! `scripts/rotoramb/machine_load.py` is the same for the Python benches.)

/// A reading of the counters; `fields` compares it with a later one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Load {
    /// All CPUs, in clock ticks: (busy without steal, steal, total, number of CPUs).
    cpu: Option<(u64, u64, u64, usize)>,
    /// This process's user + system time, in clock ticks.
    own: Option<u64>,
}

impl Load {
    pub fn now() -> Load {
        let read = |path| std::fs::read_to_string(path).unwrap_or_default();
        Load::parse(&read("/proc/stat"), &read("/proc/self/stat"))
    }

    /// A reading from the texts of /proc/stat and /proc/self/stat.
    pub fn parse(proc_stat: &str, self_stat: &str) -> Load {
        Load { cpu: cpu_ticks(proc_stat), own: own_ticks(self_stat) }
    }

    /// `others=<cores> steal=<percent> load1=<average>` from this reading to now.
    pub fn fields(&self) -> String {
        let load1 = std::fs::read_to_string("/proc/loadavg").ok().and_then(|s| s.split_whitespace().next().map(str::to_owned));
        self.fields_to(&Load::now(), load1.as_deref().unwrap_or("nan"))
    }

    /// The fields from this reading to `end`: the CPU time of the other processes in cores (0.5:
    /// half a core busy on average), the stolen share of all CPU time in percent, the load
    /// average given; `nan` where /proc could not be read.
    pub fn fields_to(&self, end: &Load, load1: &str) -> String {
        let (others, steal) = match (self.cpu, end.cpu, self.own, end.own) {
            (Some((b0, s0, t0, _)), Some((b1, s1, t1, cores)), Some(o0), Some(o1)) if t1 > t0 => {
                let per_core = (t1 - t0) as f64 / cores.max(1) as f64;
                let others = (b1 - b0).saturating_sub(o1.saturating_sub(o0)) as f64 / per_core;
                (format!("{others:.2}"), format!("{:.1}", 100.0 * (s1 - s0) as f64 / (t1 - t0) as f64))
            }
            _ => (String::from("nan"), String::from("nan")),
        };
        format!("others={others} steal={steal} load1={load1}")
    }
}

/// The first line of /proc/stat: user nice system idle iowait irq softirq steal (guest time is in
/// user); and the number of `cpuN` lines.
fn cpu_ticks(stat: &str) -> Option<(u64, u64, u64, usize)> {
    let cores = stat.lines().filter(|l| l.starts_with("cpu") && l.as_bytes().get(3).is_some_and(u8::is_ascii_digit)).count();
    let line = stat.lines().find(|l| l.starts_with("cpu "))?;
    let v: Vec<u64> = line.split_whitespace().skip(1).take(8).map(|x| x.parse().ok()).collect::<Option<_>>()?;
    if v.len() < 8 {
        return None;
    }
    let (idle, iowait, steal) = (v[3], v[4], v[7]);
    let total: u64 = v.iter().sum();
    Some((total - idle - iowait - steal, steal, total, cores))
}

/// utime + stime of /proc/self/stat (fields 14 and 15, after the parenthesised command name).
fn own_ticks(stat: &str) -> Option<u64> {
    let rest = &stat[stat.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    // After the name: state is field 3, so utime (14) and stime (15) are at 11 and 12 here.
    Some(f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?)
}
