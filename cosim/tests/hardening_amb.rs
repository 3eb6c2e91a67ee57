//! The controller FMU under an adversarial master, through the fmi2 functions in-process: start
//! times, corrupted FMU states, parameter combinations, long messages, readable numbers. Every
//! call returns in bounded time, refuses with fmi2Error and a logged reason, and leaves the
//! instance usable.

mod master;

use std::time::{Duration, Instant};

use fmi_slave::model_description::ModelDescription;
use fmi_slave::Status;
use fmu_amb::fmu::{guid, model_description, AmbFmu, MODEL_IDENTIFIER};
use master::{forged, vr, Master};

const TEST_STAND: &[u8] = include_bytes!("../../examples/test-stand.toml");
const RSM: &[u8] = include_bytes!("../../examples/rsm.toml");
const T2: f64 = 1e-4;

fn table(machine_toml: &[u8]) -> ModelDescription {
    let machine = machine::Machine::from_bytes(machine_toml).expect("example machine");
    let cfg = fmu_amb::from_machine::controller_config(&machine).expect("controller");
    model_description(&cfg, MODEL_IDENTIFIER, &guid(machine_toml)).expect("table")
}

fn controller(machine_toml: &[u8]) -> Master<AmbFmu> {
    let m = Master::with_guid(machine_toml, &guid(machine_toml));
    assert!(!m.c.is_null(), "{:?}", m.records());
    m
}

/// Runs `f`, asserting it returns within `limit` wall-clock time.
fn bounded<R>(limit: f64, what: &str, f: impl FnOnce() -> R) -> R {
    let start = Instant::now();
    let r = f();
    let took = start.elapsed();
    assert!(took < Duration::from_secs_f64(limit), "{what} took {took:?}");
    r
}

#[test]
fn start_times_initialise_in_bounded_time_or_are_refused() {
    let md = table(TEST_STAND);
    let latest = fmi_slave::latest_resolved_time(T2);
    // Far beyond any T2's reach: refused by fmi2SetupExperiment.
    for start in [2e15, 1e300, -1e300] {
        let fmu = controller(TEST_STAND);
        assert_eq!(bounded(1.0, "setup", || fmu.setup(start)), Status::Error);
        assert!(fmu.logged("the latest time at which T2 = 1 s is resolved"), "{:?}", fmu.records());
        fmu.init(0.0);
    }
    // Beyond the reach of this T2: refused at fmi2ExitInitializationMode, naming both, and
    // correctable there by a larger T2.
    let fmu = controller(TEST_STAND);
    assert_eq!(fmu.setup(1e9), Status::Ok);
    assert_eq!(fmu.enter(), Status::Ok);
    assert_eq!(bounded(1.0, "exit", || fmu.exit()), Status::Error);
    assert!(fmu.logged("start time 1e9 s is beyond 450359.96") && fmu.logged("T2 = 0.0001 s"), "{:?}", fmu.records());
    assert_eq!(fmu.set_real(vr(&md, "T2"), 0.5), Status::Ok, "still in Initialization Mode: {:?}", fmu.records());
    assert_eq!(bounded(1.0, "exit", || fmu.exit()), Status::Ok, "{:?}", fmu.records());
    // Just inside the limit: the same outputs as a run from 0, sample by sample.
    let from_zero = controller(TEST_STAND);
    let late = controller(TEST_STAND);
    let start = (0.99 * latest / T2).floor() * T2;
    from_zero.init(0.0);
    bounded(1.0, "a start just inside the limit", || late.init(start));
    let (ys, out) = (vr(&md, "lower.y.Ys"), vr(&md, "lower.y.Icc_plus"));
    for k in 0..20 {
        let y = 1e-5 * (k as f64 * 0.3).sin();
        for (fmu, t0) in [(&from_zero, 0.0), (&late, start)] {
            assert_eq!(fmu.set_real(ys, y), Status::Ok);
            assert_eq!(fmu.step(t0 + k as f64 * T2, T2), Status::Ok, "{:?}", fmu.records());
        }
        assert_eq!(from_zero.real(out), late.real(out), "step {k}: the outputs depend on the samples only");
    }
}

#[test]
fn a_step_beyond_the_resolved_time_terminates() {
    let fmu = controller(TEST_STAND);
    let latest = fmi_slave::latest_resolved_time(T2);
    let start = (latest / T2).floor() * T2 - T2;
    fmu.init(start);
    assert_eq!(fmu.step(start, 0.5), Status::Discard);
    assert!(fmu.logged("the step's end: start time"), "{:?}", fmu.records());
}

/// The serialized state of a controller set up at the distinctive start time 0.123456789 s.
fn state_at_distinctive_start(fmu: &Master<AmbFmu>) -> Vec<u8> {
    fmu.init(0.123456789);
    fmu.state_bytes()
}

#[test]
fn corrupted_controller_states_are_refused_in_bounded_time() {
    let fmu = controller(TEST_STAND);
    let bytes = state_at_distinctive_start(&fmu);
    let md = table(TEST_STAND);
    // An infinite start time used to hang fmi2DeSerializeFMUstate.
    let endless = forged(&bytes, 0.123456789, f64::INFINITY);
    assert_eq!(bounded(1.0, "deserialize", || fmu.restore(&endless)), Status::Error);
    assert!(fmu.logged("start time inf s is beyond"), "{:?}", fmu.records());
    // A gain outside its declared range: refused at the set, the instance as it was.
    let a_pr = vr(&md, "lower.y.A_pr");
    let gain = fmu.real(a_pr);
    let wild = forged(&bytes, gain, 1e300);
    assert_eq!(fmu.restore(&wild), Status::Error);
    assert!(fmu.logged(".A_pr': 1e300 is outside its range [-1e9, 1e9]"), "{:?}", fmu.records());
    assert_eq!(fmu.real(a_pr), gain);
    // A clock far from the communication point: refused by the clock check.
    let mut clock = bytes.clone();
    let clock_at = find_clock(&clock);
    clock[clock_at..clock_at + 8].copy_from_slice(&(u64::MAX / 2).to_le_bytes());
    master::reseal(&mut clock);
    assert_eq!(bounded(1.0, "restore", || fmu.restore(&clock)), Status::Error);
    assert!(fmu.logged("does not belong to the time"), "{:?}", fmu.records());
    // The instance still steps from where it was (warning once about its instants off the step grid).
    assert!(matches!(fmu.step(0.123456789, T2), Status::Ok | Status::Warning), "{:?}", fmu.records());
}

/// The offset of the first channel's `next_update` in a serialized controller state: the word
/// after the controller header's magic, version and channel count, then y_s and excitation.
fn find_clock(bytes: &[u8]) -> usize {
    let magic = u64::from_le_bytes(*b"AMBCTRL\0").to_le_bytes();
    let header = bytes.windows(8).position(|w| w == magic).expect("the controller's state");
    header + 8 * (3 + 2)
}

#[test]
fn i0_above_imax_is_refused_at_initialization_and_correctable() {
    let md = table(TEST_STAND);
    let fmu = controller(TEST_STAND);
    assert_eq!(fmu.setup(0.0), Status::Ok);
    assert_eq!(fmu.enter(), Status::Ok);
    let (i0, imax, out) = (vr(&md, "lower.z.I0"), vr(&md, "lower.z.Imax"), vr(&md, "lower.z.Icc_plus"));
    assert_eq!(fmu.set_real(i0, 4.0), Status::Ok, "each value alone is in range");
    assert_eq!(fmu.get_real(out).0, Status::Error, "no outputs for an invalid combination");
    assert_eq!(fmu.exit(), Status::Error);
    assert!(fmu.logged("lower.z.I0 = 4 A must be below lower.z.Imax = 3 A"), "{:?}", fmu.records());
    assert_eq!(fmu.set_real(imax, 6.0), Status::Ok, "still in Initialization Mode: {:?}", fmu.records());
    assert_eq!(fmu.exit(), Status::Ok, "{:?}", fmu.records());
    assert_eq!(fmu.real(out), 4.0, "I_cc(+) = I0 before any sample");
}

#[test]
fn numbers_in_messages_are_short() {
    let md = table(TEST_STAND);
    let fmu = controller(TEST_STAND);
    assert_eq!(fmu.set_real(vr(&md, "T2"), 1e-300), Status::Error);
    assert!(fmu.logged("variable 'T2': 1e-300 is outside its range [1e-7, 1]"), "{:?}", fmu.records());
    assert_eq!(fmu.set_real(vr(&md, "lower.y.I0"), 1e300), Status::Ok);
    fmu.setup(0.0);
    fmu.enter();
    assert_eq!(fmu.exit(), Status::Error);
    assert!(fmu.logged("lower.y.I0 = 1e300 A must be below lower.y.Imax = 3 A"), "{:?}", fmu.records());
    assert!(fmu.records().iter().all(|(_, text)| text.len() < 400), "{:?}", fmu.records());
}

#[test]
fn the_warning_about_inexact_samples_reaches_the_logger_whole() {
    let fmu = controller(RSM);
    fmu.log_all();
    fmu.init(0.0);
    // [0.4, 1.1] T2 holds every channel's first inexact instant: T2 or the 50 us offset.
    assert_eq!(fmu.step(0.0, 0.4 * T2), Status::Ok, "{:?}", fmu.records());
    assert_eq!(fmu.step(0.4 * T2, 0.7 * T2), Status::Warning);
    let pieces: Vec<String> = fmu.records().into_iter().filter(|(s, _)| *s == Status::Warning).map(|(_, t)| t).collect();
    assert!(pieces.len() > 1, "ten channels' lines do not fit one 1000-byte piece: {:?}", fmu.records());
    assert!(pieces.iter().all(|p| p.len() <= fmi_slave::logging::PIECE), "{pieces:?}");
    let text = pieces.join("\n");
    for channel in ["AMB1.y", "AMB2.z", "AMB4.z", "tc_axial.x", "gen_axial.x"] {
        assert!(text.contains(&format!("channel {channel}: sample instant")), "{channel} in {text}");
    }
    assert!(text.contains("(reported once per channel)"));
}

/// The offset of the model's own bytes (their u64 length) in a controller FMU's serialized
/// state: after the identifier "fmu_amb" and the 38-character GUID (each with its u64 length),
/// the phase byte, three times and the terminate flag.
const MODEL_BYTES: usize = master::BODY + (8 + 7) + (8 + 38) + 1 + 24 + 1;

#[test]
fn a_controller_state_of_another_machine_is_refused() {
    let ours = controller(TEST_STAND);
    ours.init(0.0);
    let bytes = ours.state_bytes();
    let theirs = controller(RSM);
    theirs.init(0.0);
    let mut spliced = bytes[..MODEL_BYTES].to_vec();
    spliced.extend_from_slice(&theirs.state_bytes()[MODEL_BYTES..]);
    master::reseal(&mut spliced);
    assert_eq!(ours.restore(&spliced), Status::Error);
    assert!(ours.logged("its bearings are not this machine's"), "{:?}", ours.records());
    assert_eq!(ours.step(0.0, T2), Status::Ok, "{:?}", ours.records());
}
