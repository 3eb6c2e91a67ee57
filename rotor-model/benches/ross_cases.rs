//! The rotors of the ROSS comparison (`scripts/bench`, docs/benchmarks.md), timed with
//! `std::time::Instant`: the modal model (FE assembly, eigen-solution, every modal matrix) of
//! Friswell's example 5.9.1 at 6 and 48 elements and of the same rotor at 500 elements, and its
//! Campbell diagram at 20 and 100 speeds. Each figure is the median of at least five runs after a
//! warm-up. Prints one machine-readable line per figure:
//!
//! ```text
//! modal case=<name> elements=<n> dofs=<n> modes=<K> runs=<n> median_s=<t> min_s=<t> max_s=<t>
//! campbell case=<name> speeds=<n> runs=<n> median_s=<t> ... pencil_median_s=<t>
//! freq case=<name> rpm=<r> w=<w1>,<w2>,...   (the first six whirl frequencies, rad/s)
//! ```
//!
//! The timed lines end with `others=<cores> steal=<%> load1=<x>` (tests/src/load.rs). With
//! `--once <case>` (friswell6, friswell48, uniform500, campbell20, campbell100) it runs that
//! figure's computation once, untimed, for `valgrind --tool=callgrind`
//! (scripts/rotoramb/bench_profile.py).
//!
//! Run with `cargo bench -p rotor-model --bench ross_cases` (or `scripts/bench`, which also runs ROSS).

use machine::Machine;
use rotor_model::{campbell, ModalModel};
use std::hint::black_box;
use std::time::{Duration, Instant};

#[path = "../../tests/src/load.rs"]
mod load;
use load::Load;

/// ROSS's steel (`ross.materials.steel`): E = 211 GPa, G = 81.2 GPa, rho = 7810 kg/m^3.
const STEEL: &str = "[materials.steel]\nE = 211e9\nG = 81.2e9\nnu = 0.29926108\nrho = 7810\n";

/// Modes K kept in the modal basis (as rotor-model/tests/textbook_rotors.rs).
const MODES: usize = 14;

/// Friswell 5.9.1: a 1.5 m, 50 mm steel shaft on two isotropic 1 MN/m bearings at its ends, disks
/// of 280 and 350 mm (70 mm thick, 50 mm bore) at 0.5 and 1.0 m; the shaft as three 0.5 m sections
/// of `elements` finite elements each (so the disks sit on nodes whatever the count).
fn friswell_text(elements: [u32; 3]) -> String {
    let mut t = format!("name = \"friswell\"\norientation = \"horizontal\"\ngravity = 0\n[modal]\nmodes = {MODES}\n{STEEL}\n");
    for n in elements {
        t += &format!("[[section]]\nlength = 0.5\nouter_diameter = 0.05\nmaterial = \"steel\"\nelements = {n}\n");
    }
    for (x, d) in [(0.5, 0.28), (1.0, 0.35)] {
        t += &format!(
            "[[disk]]\nposition = {x}\ngeometry = {{ outer_diameter = {d}, inner_diameter = 0.05, thickness = 0.07, material = \"steel\" }}\n"
        );
    }
    for x in [0.0, 1.5] {
        t += &format!("[[support]]\nposition = {x}\nstiffness = 1e6\n");
    }
    t
}

fn rpm(r: f64) -> f64 {
    r * std::f64::consts::PI / 30.0
}

/// Times `f` `runs` times after one warm-up call; at least 5 runs, more while they take under `budget`.
fn time<T>(budget: Duration, mut f: impl FnMut() -> T) -> Vec<f64> {
    black_box(f());
    let mut times = Vec::new();
    let start = Instant::now();
    while times.len() < 5 || (start.elapsed() < budget && times.len() < 1001) {
        let t = Instant::now();
        black_box(f());
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    times
}

fn stats(times: &[f64]) -> String {
    let median = if times.len() % 2 == 1 {
        times[times.len() / 2]
    } else {
        0.5 * (times[times.len() / 2 - 1] + times[times.len() / 2])
    };
    format!("runs={} median_s={median:.6e} min_s={:.6e} max_s={:.6e}", times.len(), times[0], times[times.len() - 1])
}

fn first_whirl(m: &Machine, speed: f64) -> Vec<f64> {
    let (_, _, model) = ModalModel::build(m).unwrap();
    let w = campbell::modal_whirl(model.modal_mass, &model.gyroscopic, &model.conservative_stiffness(), speed).unwrap();
    let mut all: Vec<f64> = w.forward.iter().chain(&w.backward).copied().collect();
    all.sort_by(f64::total_cmp);
    all.truncate(6);
    all
}

const CASES: [(&str, [u32; 3]); 3] = [("friswell6", [2, 2, 2]), ("friswell48", [16, 16, 16]), ("uniform500", [167, 167, 166])];

/// The speeds of a Campbell diagram of `count` speeds, 0 to 4000 rpm.
fn campbell_speeds(count: usize) -> Vec<f64> {
    (0..count).map(|i| rpm(4000.0) * i as f64 / (count - 1) as f64).collect()
}

/// What a Campbell row times: the modal model from the machine, then the diagram (what ROSS's
/// run_campbell does from its Rotor).
fn campbell_from_machine(machine: &Machine, speeds: &[f64]) -> Vec<campbell::CampbellPoint> {
    let (_, _, model) = ModalModel::build(machine).unwrap();
    campbell::campbell(model.modal_mass, &model.gyroscopic, &model.conservative_stiffness(), speeds).unwrap()
}

/// `--once <case>`: the row's computation once, from the parsed machine (for callgrind, which
/// counts from `computation` on: the machine text is parsed before).
fn once(case: &str) {
    if let Some(count) = case.strip_prefix("campbell") {
        let machine = Machine::from_toml(&friswell_text([2, 2, 2])).unwrap();
        let speeds = campbell_speeds(count.parse().expect("campbell<speeds>"));
        black_box(computation(|| campbell_from_machine(&machine, &speeds)));
    } else {
        let (_, elements) = CASES.iter().find(|(n, _)| *n == case).unwrap_or_else(|| panic!("no case {case}"));
        let machine = Machine::from_toml(&friswell_text(*elements)).unwrap();
        black_box(computation(|| ModalModel::build(&machine).unwrap()));
    }
}

/// The measured computation of `--once`, by this name for callgrind's `--toggle-collect`.
#[inline(never)]
fn computation<T>(f: impl FnOnce() -> T) -> T {
    f()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Some(i) = args.iter().position(|a| a == "--once") {
        once(&args[i + 1]);
        return;
    }
    // `cargo bench` passes `--bench`; a filter argument picks cases by name.
    let filter: Vec<String> = args.into_iter().filter(|a| !a.starts_with("--")).collect();
    let wanted = |name: &str| filter.is_empty() || filter.iter().any(|f| name.contains(f.as_str()));
    let budget = Duration::from_secs(2);
    for (name, elements) in CASES {
        if !wanted(name) {
            continue;
        }
        let machine = Machine::from_toml(&friswell_text(elements)).unwrap();
        let (fe, basis, _) = ModalModel::build(&machine).unwrap();
        let n: u32 = elements.iter().sum();
        let load = Load::now();
        let times = time(budget, || ModalModel::build(&machine).unwrap());
        println!("modal case={name} elements={n} dofs={} modes={} {} {}", fe.dofs(), basis.len(), stats(&times), load.fields());
        for r in [0.0, 4000.0] {
            let w: Vec<String> = first_whirl(&machine, rpm(r)).iter().map(|w| format!("{w:.6}")).collect();
            println!("freq case={name} rpm={r} w={}", w.join(","));
        }
    }
    let name = "friswell6";
    if wanted("campbell") || wanted(name) {
        let machine = Machine::from_toml(&friswell_text([2, 2, 2])).unwrap();
        for count in [20usize, 100] {
            let speeds = campbell_speeds(count);
            let load = Load::now();
            let full = time(budget, || campbell_from_machine(&machine, &speeds));
            let load = load.fields();
            // The diagram alone from a built modal model.
            let (_, _, model) = ModalModel::build(&machine).unwrap();
            let stiffness = model.conservative_stiffness();
            let pencil = time(budget, || campbell::campbell(model.modal_mass, &model.gyroscopic, &stiffness, &speeds).unwrap());
            let p = stats(&pencil);
            let pm = p.split(' ').find(|s| s.starts_with("median_s=")).unwrap().trim_start_matches("median_s=");
            println!("campbell case={name} speeds={count} {} pencil_median_s={pm} {load}", stats(&full));
        }
    }
}
