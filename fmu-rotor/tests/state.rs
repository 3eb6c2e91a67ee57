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
