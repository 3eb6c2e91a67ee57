//! Real-time factor of the two FMUs co-simulated through the FMI 2.0 C interface from Rust (the
//! `fmi` crate, rust-fmi), as an independent master runs them: 10 kHz communication steps, every
//! rotor output connected to the controller input of the same name and back, switching or
//! averaged amplifiers, retainers enabled. Run with `cargo bench -p integration-tests`.

use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::fmi2::schema::Causality;
use integration_tests::{example_fmus, init, Fmu};
use std::time::Instant;

fn connections(from: &Fmu, to: &Fmu) -> (Vec<u32>, Vec<u32>) {
    let outputs = from.reals(Causality::Output);
    to.reals(Causality::Input).into_iter().filter(|n| outputs.contains(n)).map(|n| (from.vr(&n), to.vr(&n))).unzip()
}

fn real_time_factor(example: &str, averaged: bool, seconds: f64) -> (f64, f64) {
    let fmus = example_fmus(example);
    let (rotor, amb) = (Fmu::load(&fmus.rotor), Fmu::load(&fmus.amb));
    let mut r = rotor.import.instantiate_cs("rotor", false, false).expect("instantiate rotor");
    let mut a = amb.import.instantiate_cs("amb", false, false).expect("instantiate amb");
    init(&mut r, &rotor, &[("amplifier.averaged", averaged)]);
    init(&mut a, &amb, &[]);
    let (r_out, a_in) = connections(&rotor, &amb);
    let (a_out, r_in) = connections(&amb, &rotor);
    let (mut to_amb, mut to_rotor) = (vec![0.0; r_out.len()], vec![0.0; a_out.len()]);
    let h = 1e-4;
    let n = (seconds / h).round() as usize;
    let start = Instant::now();
    for k in 0..n {
        r.get_real(&r_out, &mut to_amb).expect("get");
        a.set_real(&a_in, &to_amb).expect("set");
        a.get_real(&a_out, &mut to_rotor).expect("get");
        r.set_real(&r_in, &to_rotor).expect("set");
        let t = k as f64 * h;
        r.do_step(t, h, true).expect("rotor doStep");
        a.do_step(t, h, true).expect("amb doStep");
    }
    let wall = start.elapsed().as_secs_f64();
    (seconds / wall, wall / n as f64 * 1e6)
}

fn main() {
    println!("{:<44} {:>10} {:>16}", "FMUs through fmi2 (10 kHz communication)", "x realtime", "us per step");
    for (name, example) in [("test stand", "test-stand"), ("RSM", "rsm")] {
        for averaged in [false, true] {
            let mut runs: Vec<(f64, f64)> = (0..5).map(|_| real_time_factor(example, averaged, 2.0)).collect();
            runs.sort_by(|x, y| x.0.total_cmp(&y.0));
            let (rtf, per_step) = runs[2];
            let amp = if averaged { "averaged" } else { "switching" };
            println!("{:<44} {:>10.1} {:>16.2}", format!("{name}, {amp} amplifiers (median of 5)"), rtf, per_step);
        }
    }
}
