//! FMU states: get/set/free, bit-identical continuation, serialization and its header checks.

use std::ptr::null_mut;

use fmi_slave::abi::fmi2FMUstate;
use fmi_slave::Status;

use crate::host::Host;
use crate::spring::*;
use crate::*;

const STEPS: [f64; 3] = [0.01, 0.013, 0.007];

#[test]
fn restored_state_continues_bit_identically() {
    let host = Host::new();
    let fmu = host.fmu("restore");
    assert_eq!(fmu.set_real(VR_F, 0.5), Status::Ok);
    fmu.init();
    let (_, t) = fmu.run(0.0, 50, &STEPS);
    let saved = fmu.get_state();
    let (first, t_end) = fmu.run(t, 100, &STEPS);
    assert_eq!(fmu.set_state(saved), Status::Ok);
    assert_eq!(fmu.integer(VR_STEPS), 50);
    assert_eq!(fmu.step(t_end, 0.01), Status::Error, "the communication point is restored too");
    let (second, _) = fmu.run(t, 100, &STEPS);
    assert_eq!(first, second);
    fmu.free_state(saved);
}

#[test]
fn get_fmu_state_overwrites_a_given_state() {
    let host = Host::new();
    let fmu = host.fmu("overwrite");
    fmu.init();
    let mut s = fmu.get_state();
    let original = s;
    let (_, t) = fmu.run(0.0, 10, &STEPS);
    assert_eq!(unsafe { fmi2GetFMUstate(fmu.c, &mut s) }, Status::Ok);
    assert_eq!(s, original, "the same handle is reused");
    let (after, _) = fmu.run(t, 5, &STEPS);
    assert_eq!(fmu.set_state(s), Status::Ok);
    assert_eq!(fmu.run(t, 5, &STEPS).0, after);
    fmu.free_state(s);
}

#[test]
fn serialized_state_restores_into_a_fresh_instance() {
    let host = Host::new();
    let source = host.fmu("source");
    assert_eq!(source.set_real(VR_K, 7.5), Status::Ok);
    source.init();
    assert_eq!(source.set_real(VR_C, 0.77), Status::Ok);
    let (_, t) = source.run(0.0, 50, &STEPS);
    let saved = source.get_state();
    let bytes = source.serialize(saved);
    source.free_state(saved);

    let fresh = host.fmu("fresh");
    let (status, handle) = fresh.deserialize(&bytes);
    assert_eq!(status, Status::Ok, "{:?}", host.records());
    assert_eq!(fresh.set_state(handle), Status::Ok);
    assert_eq!(fresh.real(VR_K), 7.5);
    assert_eq!(fresh.real(VR_C), 0.77);
    assert_eq!(fresh.run(t, 100, &STEPS), source.run(t, 100, &STEPS));
    fresh.free_state(handle);
}

#[test]
fn serialization_round_trips_to_the_same_bytes() {
    let host = Host::new();
    let fmu = host.fmu("bytes");
    fmu.init();
    fmu.run(0.0, 7, &STEPS);
    let s = fmu.get_state();
    let bytes = fmu.serialize(s);
    let (status, back) = fmu.deserialize(&bytes);
    assert_eq!(status, Status::Ok);
    assert_eq!(fmu.serialize(back), bytes);
    assert_eq!(&bytes[..8], b"FMISLAVE");
    fmu.free_state(s);
    fmu.free_state(back);
}

/// Writes the checksum of forged bytes, as a forger would.
fn reseal(bytes: &mut [u8]) {
    let sum = fmi_slave::model_description::checksum(&bytes[44..]);
    bytes[12..44].copy_from_slice(&sum);
}

fn deserialize_error(host: &Host, bytes: &[u8], expect: &str) {
    let fmu = host.fmu("reject");
    host.clear();
    let (status, handle) = fmu.deserialize(bytes);
    assert_eq!(status, Status::Error);
    assert!(handle.is_null());
    assert!(host.logged(expect), "{expect}: {:?}", host.records());
}

fn some_state_bytes(host: &Host) -> Vec<u8> {
    let fmu = host.fmu("bytes-source");
    fmu.init();
    let s = fmu.get_state();
    let bytes = fmu.serialize(s);
    fmu.free_state(s);
    bytes
}

#[test]
fn state_of_another_machine_file_is_rejected() {
    let host = Host::new();
    let other = Host::with_resources("other", "resources", b"another machine file\n");
    let bytes = some_state_bytes(&other);
    deserialize_error(&host, &bytes, "another machine file or build");
}

#[test]
fn state_of_another_model_is_rejected() {
    let host = Host::new();
    let mut bytes = some_state_bytes(&host);
    let id_at = 8 + 4 + 32 + 8;
    assert_eq!(&bytes[id_at..id_at + 6], b"Spring");
    bytes[id_at..id_at + 6].copy_from_slice(b"Rotor_");
    deserialize_error(&host, &bytes, "checksum does not match");
    reseal(&mut bytes);
    deserialize_error(&host, &bytes, "saved by model 'Rotor_', this is model 'Spring'");
}

#[test]
fn corrupt_or_truncated_bytes_are_rejected() {
    let host = Host::new();
    let bytes = some_state_bytes(&host);
    let mut bad_magic = bytes.clone();
    bad_magic[0] = b'X';
    deserialize_error(&host, &bad_magic, "bad magic");
    deserialize_error(&host, &bytes[..bytes.len() - 1], "checksum does not match");
    let mut shorter = bytes[..bytes.len() - 1].to_vec();
    reseal(&mut shorter);
    deserialize_error(&host, &shorter, "ends early");
    let mut longer = bytes.clone();
    longer.push(0);
    deserialize_error(&host, &longer, "checksum does not match");
    reseal(&mut longer);
    deserialize_error(&host, &longer, "unexpected bytes at the end");
    deserialize_error(&host, &bytes[..4], "too short");
}

#[test]
fn serialize_needs_the_announced_size() {
    let host = Host::new();
    let fmu = host.fmu("size");
    fmu.init();
    let s = fmu.get_state();
    let n = fmu.serialize(s).len();
    let mut buf = vec![0u8; n + 1];
    assert_eq!(unsafe { fmi2SerializeFMUstate(fmu.c, s, buf.as_mut_ptr().cast(), n + 1) }, Status::Error);
    assert!(host.logged("differs from fmi2SerializedFMUstateSize"));
    fmu.free_state(s);
}

#[test]
fn null_and_foreign_state_pointers_are_rejected() {
    let host = Host::new();
    let fmu = host.fmu("pointers");
    fmu.init();
    assert_eq!(fmu.set_state(null_mut()), Status::Error);
    assert_eq!(unsafe { fmi2GetFMUstate(fmu.c, null_mut()) }, Status::Error);
    let mut not_a_state = [0u64; 8];
    let foreign: fmi2FMUstate = not_a_state.as_mut_ptr().cast();
    assert_eq!(fmu.set_state(foreign), Status::Error);
    assert!(host.logged("not a live FMU state"));
    let mut none: fmi2FMUstate = null_mut();
    assert_eq!(unsafe { fmi2FreeFMUstate(fmu.c, &mut none) }, Status::Ok, "freeing null is a no-op");
}

#[test]
fn state_of_another_machine_handle_is_rejected_in_process() {
    let host = Host::new();
    let other = Host::with_resources("other-handle", "resources", b"another machine file\n");
    let theirs = other.fmu("theirs");
    theirs.init();
    let s = theirs.get_state();
    let ours = host.fmu("ours");
    ours.init();
    assert_eq!(ours.set_state(s), Status::Error);
    assert!(host.logged("not a live FMU state of this instance"));
    theirs.free_state(s);
}

#[test]
fn restoring_from_the_error_state_resumes_stepping() {
    let host = Host::new();
    let fmu = host.fmu("recover");
    fmu.init();
    let (_, t) = fmu.run(0.0, 5, &STEPS);
    let saved = fmu.get_state();
    assert_eq!(fmu.set_integer(VR_FAULT, FAULT_ERROR), Status::Ok);
    assert_eq!(fmu.step(t, 0.01), Status::Error);
    assert_eq!(fmu.set_state(saved), Status::Ok);
    assert_eq!(fmu.step(t, 0.01), Status::Ok);
    fmu.free_state(saved);
}

/// Offsets in the serialized bytes of the fixture: the body after magic, version and checksum;
/// its phase byte after the identifier "Spring" and the 38-character GUID, each with its length.
const BODY: usize = 44;
const PHASE: usize = BODY + 8 + 6 + 8 + 38;
const TIME: usize = PHASE + 1;
const START_TIME: usize = TIME + 8;

/// The bytes of a state with `value` (a distinctive number) replaced by `forged`, resealed.
fn forged(bytes: &[u8], value: f64, forged: f64) -> Vec<u8> {
    let pattern = value.to_le_bytes();
    let at = bytes.windows(8).position(|w| w == pattern).expect("the value is in the state");
    assert!(bytes[at + 8..].windows(8).all(|w| w != pattern), "{value} occurs once");
    let mut out = bytes.to_vec();
    out[at..at + 8].copy_from_slice(&forged.to_le_bytes());
    reseal(&mut out);
    out
}

/// A running instance with the mass set to the distinctive 2.125 kg and its state's bytes.
fn running_with_mass(host: &Host) -> (crate::host::Fmu<'_>, Vec<u8>, f64) {
    let fmu = host.fmu("forged");
    assert_eq!(fmu.set_real(VR_M, 2.125), Status::Ok);
    fmu.init();
    let (_, t) = fmu.run(0.0, 20, &STEPS);
    let s = fmu.get_state();
    let bytes = fmu.serialize(s);
    fmu.free_state(s);
    (fmu, bytes, t)
}

#[test]
fn a_restored_parameter_outside_its_range_is_refused_and_the_instance_kept() {
    let host = Host::new();
    let (fmu, bytes, t) = running_with_mass(&host);
    let twin = host.fmu("twin");
    assert_eq!(twin.set_real(VR_M, 2.125), Status::Ok);
    twin.init();
    twin.run(0.0, 20, &STEPS);
    for (mass, why) in [(f64::NAN, "variable 'spring.m': NaN is not a finite number"), (1e300, "1e300 is outside its range [0.001, 1000]")] {
        let (status, handle) = fmu.deserialize(&forged(&bytes, 2.125, mass));
        assert_eq!(status, Status::Ok, "the structure is sound: {:?}", host.records());
        host.clear();
        assert_eq!(fmu.set_state(handle), Status::Error);
        assert!(host.logged(why), "{:?}", host.records());
        assert!(host.logged("the instance is left as it was"));
        assert_eq!(fmu.real(VR_M), 2.125);
        fmu.free_state(handle);
    }
    assert_eq!(fmu.run(t, 30, &STEPS), twin.run(t, 30, &STEPS), "the refused states changed nothing");
}

#[test]
fn a_restored_state_must_be_finite_and_at_its_communication_point() {
    let host = Host::new();
    let (fmu, bytes, t) = running_with_mass(&host);
    let position = fmu.real(VR_X);
    let diverged = forged(&bytes, position, f64::INFINITY);
    deserialize_error(&host, &diverged, "position inf and velocity");
    let mut late_start = bytes.clone();
    late_start[START_TIME..START_TIME + 8].copy_from_slice(&(t + 1.0).to_le_bytes());
    reseal(&mut late_start);
    deserialize_error(&host, &late_start, "start time");
    let mut endless = bytes.clone();
    endless[TIME..TIME + 8].copy_from_slice(&f64::INFINITY.to_le_bytes());
    reseal(&mut endless);
    deserialize_error(&host, &endless, "time inf is not finite");
}

#[test]
fn phases_no_state_is_saved_in_are_refused_and_reset_still_works() {
    let host = Host::new();
    let (fmu, bytes, _) = running_with_mass(&host);
    assert_eq!(bytes[PHASE], 2, "StepComplete");
    for (code, name) in [(3u8, "StepInProgress"), (5, "StepCanceled"), (8, "Fatal")] {
        let mut bad = bytes.clone();
        bad[PHASE] = code;
        reseal(&mut bad);
        deserialize_error(&host, &bad, &format!("phase {name} cannot be restored"));
    }
    assert_eq!(unsafe { fmi2Reset(fmu.c) }, Status::Ok);
    fmu.init();
    assert_eq!(fmu.step(0.0, 0.01), Status::Ok);
}

#[test]
fn fmu_states_still_allocated_are_freed_with_the_instance() {
    let host = Host::new();
    let before = live_states();
    for _ in 0..3 {
        let fmu = host.fmu("leaves-states");
        fmu.init();
        let states: Vec<_> = (0..5).map(|_| fmu.get_state()).collect();
        let bytes = fmu.serialize(states[0]);
        let (status, _) = fmu.deserialize(&bytes);
        assert_eq!(status, Status::Ok);
        assert_eq!(live_states(), before + 2 + 6, "the instance's state, its reset copy and six FMU states");
    }
    assert_eq!(live_states(), before, "fmi2FreeInstance freed the states the master left");
}
