//! The FMU state of the rotor model: serialized after 100 steps with everything in motion
//! (switching amplifiers, spin, imbalance, a contact), read into a fresh instance, it continues
//! bit-identically.

mod common;
use common::*;
use fmi_slave::bytes::{ByteReader, ByteWriter};
use fmi_slave::CoSimModel;

fn outputs(f: &mut fmu_rotor::RotorFmu) -> Vec<f64> {
    let names = ["A.y.Ys", "B.z.Ys", "A.y.plus.current", "B.z.minus.voltage", "rA.contact_force", "spin.speed", "spin.angle", "modal_energy"];
    names.iter().map(|n| f.get(n).unwrap()).collect()
}

#[test]
fn serialized_state_continues_bit_identically_in_a_fresh_instance() {
    let toml = bench_rotor(9.81, "");
    let mut f = fmu(&toml);
    f.set("spin.initial_speed", 200.0).unwrap();
    f.set("A.y.fault.t_fail", 0.004).unwrap();
    f.set_flag("A.y.fault.no_force", true).unwrap();
    f.initialize().unwrap();
    let t = run(&mut f, 0.0, 100.0 * 1e-4, 1e-4, |_, _| {});
    let mut w = ByteWriter::new();
    fmu_rotor::RotorFmu::write_state(&f.save_state(), &mut w);
    let bytes = w.into_bytes();
    let state = fmu_rotor::RotorFmu::read_state(&mut ByteReader::new(&bytes)).unwrap();
    let mut fresh = fmu(&toml);
    fresh.restore_state(&state);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    run(&mut f, t, 200.0 * 1e-4, 1e-4, |_, f| a.push(outputs(f)));
    run(&mut fresh, t, 200.0 * 1e-4, 1e-4, |_, f| b.push(outputs(f)));
    assert_eq!(a.len(), 200);
    for (x, y) in a.iter().zip(&b) {
        for (u, v) in x.iter().zip(y) {
            assert_eq!(u.to_bits(), v.to_bits(), "{x:?} vs {y:?}");
        }
    }
    // Something happened in the continuation: the failed axis let the rotor fall onto rA.
    assert!(a.iter().any(|o| o[4] > 0.0), "the rotor must touch the retainer");
}

/// An axis failure switched on at a communication point of a running instance (the tunable
/// fault a campaign injects after a healthy run-in) acts exactly as the same failure set before
/// initialization: the two runs agree bit for bit, before and after the failure.
#[test]
fn axis_failure_switched_on_while_running_equals_the_same_failure_set_before_initialization() {
    let toml = bench_rotor(9.81, "");
    let h = 1e-4;
    let t_fail = 50.0 * h;
    let mut planned = fmu(&toml);
    planned.set("spin.initial_speed", 200.0).unwrap();
    planned.set("A.y.fault.t_fail", t_fail).unwrap();
    planned.set_flag("A.y.fault.no_force", true).unwrap();
    planned.initialize().unwrap();
    let mut injected = fmu(&toml);
    injected.set("spin.initial_speed", 200.0).unwrap();
    injected.initialize().unwrap();
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let t = run(&mut planned, 0.0, t_fail, h, |_, f| a.push(outputs(f)));
    run(&mut injected, 0.0, t_fail, h, |_, f| b.push(outputs(f)));
    injected.set("A.y.fault.t_fail", t_fail).unwrap();
    injected.set_flag("A.y.fault.no_force", true).unwrap();
    run(&mut planned, t, 150.0 * h, h, |_, f| a.push(outputs(f)));
    run(&mut injected, t, 150.0 * h, h, |_, f| b.push(outputs(f)));
    assert_eq!(a.len(), 200);
    for (x, y) in a.iter().zip(&b) {
        for (u, v) in x.iter().zip(y) {
            assert_eq!(u.to_bits(), v.to_bits(), "{x:?} vs {y:?}");
        }
    }
    assert!(a.iter().any(|o| o[4] > 0.0), "the failed axis lets the rotor fall onto rA");
}

/// The outputs a step does not leave behind (forces, currents, contacts) are evaluated when read;
/// the evaluation leaves the state as it is. Two runs, one reading every output at every
/// communication point and one reading only the sensors, agree bit for bit, through a failed axis,
/// the fall onto a retainer and a linear bearing with damping (both read velocities at the
/// communication point, where the last half turn of the gyroscopic flow is still pending).
#[test]
fn reading_the_outputs_does_not_change_the_run() {
    let toml = bench_rotor(9.81, "");
    let start = || {
        let mut f = fmu(&toml);
        f.set("spin.initial_speed", 300.0).unwrap();
        f.set("A.y.fault.t_fail", 0.002).unwrap();
        f.set_flag("A.y.fault.no_force", true).unwrap();
        f.set_flag("B.linear", true).unwrap();
        f.set("B.k_linear", 2e6).unwrap();
        f.set("B.d_linear", 300.0).unwrap();
        f.initialize().unwrap();
        f
    };
    let every = ["A.y.force", "A.z.force", "B.y.force", "A.y.plus.current", "A.z.minus.current", "rA.contact_force", "rB.contact_force"];
    let sensors = ["A.y.Ys", "A.z.Ys", "B.y.Ys", "B.z.Ys"];
    let (mut reading, mut sparing) = (start(), start());
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let mut touching = 0;
    let h = 1e-4;
    run(&mut reading, 0.0, 200.0 * h, h, |_, f| {
        let outputs: Vec<f64> = every.iter().map(|n| f.get(n).unwrap()).collect();
        touching += usize::from(outputs[5] > 0.0);
        a.push(sensors.iter().map(|n| f.get(n).unwrap()).collect::<Vec<_>>());
    });
    run(&mut sparing, 0.0, 200.0 * h, h, |_, f| b.push(sensors.iter().map(|n| f.get(n).unwrap()).collect::<Vec<_>>()));
    assert!(touching > 10, "the failed axis lets the rotor fall onto rA ({touching} points in contact)");
    for (x, y) in a.iter().zip(&b) {
        for (u, v) in x.iter().zip(y) {
            assert_eq!(u.to_bits(), v.to_bits(), "{x:?} vs {y:?}");
        }
    }
    for name in every.iter().chain(&["spin.speed", "modal_energy"]) {
        let (u, v) = (reading.get(name).unwrap(), sparing.get(name).unwrap());
        assert_eq!(u.to_bits(), v.to_bits(), "{name}: {u} vs {v}");
    }
    // The linear bearing's force, evaluated when read, is its law -k y - d y' at the
    // communication point: against a central difference of the displacement over the smooth
    // part of the run before the failure (truncation (omega h)^2 / 6, below 1e-3 here).
    let mut fresh = start();
    let (mut y, mut force) = (Vec::new(), Vec::new());
    run(&mut fresh, 0.0, 20.0 * h, h, |_, f| {
        y.push(f.get("B.y.displacement").unwrap());
        force.push(f.get("B.y.force").unwrap());
    });
    let damping: Vec<(f64, f64)> = (1..19).map(|i| (force[i] + 2e6 * y[i], -300.0 * (y[i + 1] - y[i - 1]) / (2.0 * h))).collect();
    let largest = damping.iter().map(|d| d.1.abs()).fold(0.0, f64::max);
    assert!(largest > 1e-3, "the damping force must show ({largest} N)");
    for (found, expected) in damping {
        assert!((found - expected).abs() < 0.01 * largest, "damping force {found} N, expected {expected} N");
    }
}
