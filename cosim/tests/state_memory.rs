//! FMU states a master leaves allocated at fmi2FreeInstance are freed with the instance (the
//! standard lets a master drop them there): many cycles of instantiate, step, five states,
//! free do not grow the process. Its own test binary, so that no other test's memory counts;
//! `scripts/valgrind` runs it under memcheck with fewer cycles (`STATE_CYCLES`).

mod master;

use fmi_slave::CoSimModel;
use fmu_amb::fmu::AmbFmu;
use fmu_rotor::RotorFmu;
use master::Master;

const TEST_STAND: &[u8] = include_bytes!("../../examples/test-stand.toml");

/// The resident set size of this process (bytes), from /proc/self/statm.
fn resident_bytes() -> f64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("/proc/self/statm");
    let pages: f64 = statm.split_whitespace().nth(1).and_then(|p| p.parse().ok()).expect("resident pages");
    pages * 4096.0
}

/// One cycle: an instance, 10 steps, five FMU states and a deserialized sixth, none freed.
fn cycle<M: CoSimModel>(guid: &str, h: f64) -> usize {
    let fmu = Master::<M>::with_guid(TEST_STAND, guid);
    fmu.init(0.0);
    for k in 0..10 {
        assert!(matches!(fmu.step(k as f64 * h, h), fmi_slave::Status::Ok | fmi_slave::Status::Warning));
    }
    let states: Vec<_> = (0..5).map(|_| fmu.get_state()).collect();
    let bytes = fmu.serialize(states[0]);
    let (status, _) = fmu.deserialize(&bytes);
    assert_eq!(status, fmi_slave::Status::Ok);
    bytes.len()
}

#[test]
fn states_left_at_free_instance_do_not_accumulate() {
    let (rotor, amb) = (fmu_rotor::guid(TEST_STAND), fmu_amb::fmu::guid(TEST_STAND));
    for _ in 0..50 {
        cycle::<RotorFmu>(&rotor, 1e-4);
        cycle::<AmbFmu>(&amb, 1e-4);
    }
    let before = resident_bytes();
    let cycles: usize = std::env::var("STATE_CYCLES").ok().and_then(|c| c.parse().ok()).unwrap_or(400);
    let mut state_bytes = 0;
    for _ in 0..cycles {
        state_bytes = cycle::<RotorFmu>(&rotor, 1e-4) + cycle::<AmbFmu>(&amb, 1e-4);
    }
    let growth = resident_bytes() - before;
    // Leaked, six states a cycle of both FMUs would be at least their serialized size (the
    // states in memory are larger: 96 kB a cycle leaked). The allocator's own growth, and under
    // memcheck valgrind's, stays below 4 MB.
    let leak = (6 * cycles * state_bytes) as f64;
    let allowed = (0.1 * leak).max(4e6);
    assert!(growth < allowed, "the process grew by {growth:.0} bytes over {cycles} cycles (a leak would be {leak:.0})");
}
