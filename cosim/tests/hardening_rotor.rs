//! The rotor FMU under an adversarial master, through the fmi2 functions in-process: the GUID
//! checked before the model is built, corrupted FMU states refused as a whole, the work of one
//! fmi2DoStep bounded.

mod master;

use std::time::{Duration, Instant};

use fmi_slave::model_description::ModelDescription;
use fmi_slave::Status;
use fmu_rotor::{guid, model_description, RotorFmu};
use master::{forged, reseal, vr, Master, BODY};

const TEST_STAND: &[u8] = include_bytes!("../../examples/test-stand.toml");
const RSM: &[u8] = include_bytes!("../../examples/rsm.toml");

fn table(machine_toml: &[u8]) -> ModelDescription {
    let machine = machine::Machine::from_bytes(machine_toml).expect("example machine");
    model_description(&machine, machine_toml)
}

fn rotor(machine_toml: &[u8]) -> Master<RotorFmu> {
    let m = Master::with_guid(machine_toml, &guid(machine_toml));
    assert!(!m.c.is_null(), "{:?}", m.records());
    m
}

#[test]
fn the_guid_is_checked_before_the_model_is_built() {
    // A replaced machine file that would not even build: the master learns of the mismatch.
    let replaced = Master::<RotorFmu>::with_guid(b"name = \"not a machine\"", &guid(TEST_STAND));
    assert!(replaced.c.is_null());
    assert!(replaced.logged("GUID mismatch"), "{:?}", replaced.records());
    assert!(!replaced.logged("cannot build"), "{:?}", replaced.records());
}

/// A running test stand set up at the distinctive start time 0.0123 s, with distinctive
/// parameters, and its state after one step.
fn distinctive(md: &ModelDescription) -> (Master<RotorFmu>, Vec<u8>, f64) {
    let fmu = rotor(TEST_STAND);
    for (name, value) in [("integrator.max_step", 7.5e-5), ("lower.k_linear", 1.234e6), ("spin.initial_speed", 12.375), ("lower.y.Icc_plus", 1.0625)] {
        assert_eq!(fmu.set_real(vr(md, name), value), Status::Ok, "{name}: {:?}", fmu.records());
    }
    fmu.init(0.0123);
    let t = 0.0123 + 1e-4;
    assert_eq!(fmu.step(0.0123, 1e-4), Status::Ok, "{:?}", fmu.records());
    let bytes = fmu.state_bytes();
    (fmu, bytes, t)
}

/// Runs `f` and asserts it took less than a second.
fn quick<R>(what: &str, f: impl FnOnce() -> R) -> R {
    let start = Instant::now();
    let r = f();
    assert!(start.elapsed() < Duration::from_secs(1), "{what} took {:?}", start.elapsed());
    r
}

#[test]
fn restored_parameters_are_checked_like_set_values() {
    let md = table(TEST_STAND);
    let (fmu, bytes, t) = distinctive(&md);
    let twin_bytes = bytes.clone();
    for (value, forged_value, name) in [
        (7.5e-5, f64::NAN, "integrator.max_step"),
        (7.5e-5, 1e300, "integrator.max_step"),
        (1.234e6, f64::NAN, "lower.k_linear"),
        (12.375, f64::NAN, "spin.initial_speed"),
    ] {
        fmu.clear();
        assert_eq!(quick("restore", || fmu.restore(&forged(&bytes, value, forged_value))), Status::Error, "{name}");
        assert!(fmu.logged(&format!("variable '{name}'")) && fmu.logged("the instance is left as it was"), "{:?}", fmu.records());
    }
    assert_eq!(fmu.real(vr(&md, "integrator.max_step")), 7.5e-5);
    // The refused states changed nothing: the run continues like a twin restored from the bytes.
    let twin = rotor(TEST_STAND);
    assert_eq!(twin.restore(&twin_bytes), Status::Ok, "{:?}", twin.records());
    let y = vr(&md, "lower.y.Ys");
    for k in 0..20 {
        let tk = t + k as f64 * 1e-4;
        assert_eq!(fmu.step(tk, 1e-4), Status::Ok);
        assert_eq!(twin.step(tk, 1e-4), Status::Ok);
        assert_eq!(fmu.real(y).to_bits(), twin.real(y).to_bits());
    }
}

#[test]
fn restored_times_must_be_the_communication_point() {
    let md = table(TEST_STAND);
    let (fmu, bytes, t) = distinctive(&md);
    // The plant's own time far from its communication point (one step used to take 12 s).
    let behind = forged(&bytes, t, -1e6);
    assert_eq!(quick("restore", || fmu.restore(&behind)), Status::Error);
    assert!(fmu.logged("the plant's time -1e6 s is not the communication point"), "{:?}", fmu.records());
    // Every time moved together to 1e9 or 1e300: beyond what the amplifier clocks resolve.
    for far in [1e9, 1e300f64] {
        let mut moved = bytes.clone();
        let pattern = t.to_le_bytes();
        for at in (0..moved.len() - 7).filter(|&i| moved[i..i + 8] == pattern).collect::<Vec<_>>() {
            moved[at..at + 8].copy_from_slice(&far.to_le_bytes());
        }
        reseal(&mut moved);
        fmu.clear();
        assert_eq!(quick("restore", || fmu.restore(&moved)), Status::Error, "{far}");
        assert!(fmu.logged("the latest time at which the amplifier clocks are resolved"), "{:?}", fmu.records());
    }
    assert_eq!(fmu.step(t, 1e-4), Status::Ok, "the instance continues where it was: {:?}", fmu.records());
}

/// The offset of the model's own bytes (their u64 length) in a rotor FMU's serialized state:
/// after the identifier "fmu_rotor" and the 38-character GUID (each with its u64 length), the
/// phase byte, three times and the terminate flag.
const MODEL_BYTES: usize = BODY + (8 + 9) + (8 + 38) + 1 + 24 + 1;

#[test]
fn a_state_of_another_machine_or_with_other_lengths_is_refused_without_a_panic() {
    let md = table(TEST_STAND);
    let (fmu, bytes, t) = distinctive(&md);
    let rsm = rotor(RSM);
    rsm.init(0.0123);
    let theirs = rsm.state_bytes();
    // Their model's bytes under our header, checksum forged.
    let mut spliced = bytes[..MODEL_BYTES].to_vec();
    spliced.extend_from_slice(&theirs[MODEL_BYTES..]);
    reseal(&mut spliced);
    assert_eq!(quick("restore", || fmu.restore(&spliced)), Status::Error);
    assert!(fmu.logged("entries, this machine's has"), "{:?}", fmu.records());
    // One current command fewer, with its length: a shorter vector that still parses.
    let first = master::last_position(&bytes, 1.0625);
    let count = u64::from_le_bytes(bytes[first - 8..first].try_into().expect("8 bytes"));
    assert_eq!(count, 10, "the test stand's ten magnets");
    let mut shorter = bytes[..first - 8].to_vec();
    shorter.extend_from_slice(&(count - 1).to_le_bytes());
    shorter.extend_from_slice(&bytes[first..first + 8 * 9]);
    shorter.extend_from_slice(&bytes[first + 8 * 10..]);
    reseal(&mut shorter);
    fmu.clear();
    assert_eq!(quick("restore", || fmu.restore(&shorter)), Status::Error);
    assert!(fmu.logged("refused"), "{:?}", fmu.records());
    assert!(!fmu.logged("panicked"), "{:?}", fmu.records());
    assert_eq!(fmu.step(t, 1e-4), Status::Ok, "{:?}", fmu.records());
}

/// The RSM with its magnets off (all current commands 0) at 377 rad/s and the internal step
/// `max_step`, initialized.
fn dropped_rsm(max_step: f64) -> (Master<RotorFmu>, ModelDescription) {
    let md = table(RSM);
    let fmu = rotor(RSM);
    let commands: Vec<u32> = md.variables.iter().filter(|v| v.name.contains(".Icc_")).map(|v| v.value_reference).collect();
    assert!(!commands.is_empty());
    for &c in &commands {
        assert_eq!(fmu.set_real(c, 0.0), Status::Ok);
    }
    assert_eq!(fmu.set_real(vr(&md, "integrator.max_step"), max_step), Status::Ok);
    assert_eq!(fmu.set_real(vr(&md, "spin.initial_speed"), 377.0), Status::Ok);
    fmu.init(0.0);
    (fmu, md)
}

#[test]
fn one_do_step_does_bounded_work() {
    // The rotor falls into its retainers and bounces there, every step refined: a 20 s step of
    // 1 ms internal steps needs about 4e6 step parts, 15 s of computing. It stops after the
    // budget of step parts with fmi2Discard and the time reached.
    let (fmu, _) = dropped_rsm(1e-3);
    let start = Instant::now();
    assert_eq!(fmu.step(0.0, 20.0), Status::Discard);
    let took = start.elapsed();
    assert!(took < Duration::from_secs(5), "{took:?}");
    let limit = fmu_rotor::plant::integrator::MAX_PARTS_PER_CALL;
    assert!(fmu.logged(&format!("needs more than {limit} internal steps")), "{:?}", fmu.records());
    println!("a 20 s step of the RSM on its retainers stopped after {took:?}");
}

#[test]
fn a_diverging_axial_state_is_discarded() {
    // At 10 ms internal steps the RSM's axial motion on its stops diverges: every component of
    // the state is in the finite-state check, so the step is discarded where it did, not after
    // 200 s of NaN positions with fmi2OK.
    let (fmu, _) = dropped_rsm(1e-2);
    let start = Instant::now();
    assert_eq!(fmu.step(0.0, 200.0), Status::Discard);
    assert!(start.elapsed() < Duration::from_secs(5), "{:?}", start.elapsed());
    assert!(fmu.logged("the rotor state is no longer finite"), "{:?}", fmu.records());
    let mut last_good = 0.0;
    assert_eq!(unsafe { fmi_slave::abi::get_real_status::<RotorFmu>(fmu.c, fmi_slave::abi::FMI2_LAST_SUCCESSFUL_TIME, &mut last_good) }, Status::Ok);
    assert!(last_good > 0.0 && last_good < 200.0, "{last_good}");
}
