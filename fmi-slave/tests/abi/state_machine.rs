//! Every fmi2 function in every reachable state: allowed calls are not refused as an
//! illegal sequence, every other call returns fmi2Error and logs why. The expected table
//! is transcribed from the Co-Simulation state chart of FMI 2.0 (section 4.2.4).

use std::ffi::{c_char, c_int};
use std::ptr::{null, null_mut};

use fmi_slave::abi::{fmi2FMUstate, FMI2_DO_STEP_STATUS, FMI2_LAST_SUCCESSFUL_TIME, FMI2_TERMINATED};
use fmi_slave::Status;

use crate::host::{Fmu, Host};
use crate::spring::*;
use crate::*;

#[derive(Debug, Clone, Copy, PartialEq)]
enum S {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
    Fatal,
}

const ALL: [S; 7] = [S::Instantiated, S::InitializationMode, S::StepComplete, S::StepFailed, S::Terminated, S::Error, S::Fatal];

/// The states in which the FMI 2.0 CS state chart allows each function.
fn allowed(func: &str) -> &'static [S] {
    use S::*;
    const STATE_FNS: &[S] = &[Instantiated, InitializationMode, StepComplete, StepFailed, Terminated, Error];
    const GETTERS: &[S] = &[InitializationMode, StepComplete, StepFailed, Terminated, Error];
    const SETTERS: &[S] = &[Instantiated, InitializationMode, StepComplete];
    const STATUS: &[S] = &[StepComplete, StepFailed, Terminated];
    match func {
        "fmi2SetDebugLogging" => STATE_FNS,
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => &[Instantiated],
        "fmi2ExitInitializationMode" => &[InitializationMode],
        "fmi2Terminate" => &[StepComplete, StepFailed],
        "fmi2Reset" => STATE_FNS,
        "fmi2GetReal" | "fmi2GetInteger" | "fmi2GetBoolean" | "fmi2GetString" => GETTERS,
        "fmi2SetReal" | "fmi2SetInteger" | "fmi2SetBoolean" | "fmi2SetString" => SETTERS,
        "fmi2GetFMUstate" | "fmi2SetFMUstate" | "fmi2FreeFMUstate" => STATE_FNS,
        "fmi2SerializedFMUstateSize" | "fmi2SerializeFMUstate" | "fmi2DeSerializeFMUstate" => STATE_FNS,
        "fmi2GetDirectionalDerivative" => GETTERS,
        "fmi2SetRealInputDerivatives" => SETTERS,
        "fmi2GetRealOutputDerivatives" => &[StepComplete, StepFailed, Terminated, Error],
        "fmi2DoStep" => &[StepComplete],
        "fmi2CancelStep" => &[],
        "fmi2GetStatus" | "fmi2GetRealStatus" | "fmi2GetIntegerStatus" | "fmi2GetBooleanStatus"
        | "fmi2GetStringStatus" => STATUS,
        other => panic!("no expectation for {other}"),
    }
}

/// Functions that return fmi2Error even where they are allowed (not provided).
const ALWAYS_ERROR: &[&str] = &["fmi2GetDirectionalDerivative"];

fn drive(fmu: &Fmu<'_>, to: S) {
    let fault = |f: i32, want: Status| {
        fmu.init();
        assert_eq!(fmu.set_integer(VR_FAULT, f), Status::Ok);
        assert_eq!(fmu.step(0.0, 0.1), want);
    };
    match to {
        S::Instantiated => {}
        S::InitializationMode => {
            assert_eq!(fmu.setup(), Status::Ok);
            assert_eq!(fmu.enter(), Status::Ok);
        }
        S::StepComplete => fmu.init(),
        S::StepFailed => fault(FAULT_DISCARD, Status::Discard),
        S::Terminated => {
            fmu.init();
            assert_eq!(unsafe { fmi2Terminate(fmu.c) }, Status::Ok);
        }
        S::Error => fault(FAULT_ERROR, Status::Error),
        S::Fatal => fault(FAULT_FATAL, Status::Fatal),
    }
}

/// The FMU-state arguments: a state the instance under test took right after instantiation
/// (FMU states belong to the instance that took them), and the serialized bytes of another one.
struct Donor {
    state: fmi2FMUstate,
    bytes: Vec<u8>,
}

/// Calls `func` with valid arguments.
fn call(func: &str, fmu: &Fmu<'_>, donor: &Donor) -> Status {
    let c = fmu.c;
    let mut real = 0.0;
    let mut int: c_int = 0;
    let mut string: *const c_char = null();
    let mut status = Status::Ok;
    let mut size = 0usize;
    let mut scratch = vec![0u8; donor.bytes.len()];
    let mut handle: fmi2FMUstate = null_mut();
    unsafe {
        match func {
            "fmi2SetDebugLogging" => fmi2SetDebugLogging(c, 0, 0, null()),
            "fmi2SetupExperiment" => fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
            "fmi2EnterInitializationMode" => fmi2EnterInitializationMode(c),
            "fmi2ExitInitializationMode" => fmi2ExitInitializationMode(c),
            "fmi2Terminate" => fmi2Terminate(c),
            "fmi2Reset" => fmi2Reset(c),
            "fmi2GetReal" => fmi2GetReal(c, &VR_M, 1, &mut real),
            "fmi2GetInteger" => fmi2GetInteger(c, &VR_FAULT, 1, &mut int),
            "fmi2GetBoolean" => fmi2GetBoolean(c, &VR_FORCING, 1, &mut int),
            "fmi2GetString" => fmi2GetString(c, &VR_LABEL, 1, &mut string),
            "fmi2SetReal" => fmi2SetReal(c, &VR_F, 1, &1.0),
            "fmi2SetInteger" => fmi2SetInteger(c, &VR_FAULT, 1, &0),
            "fmi2SetBoolean" => fmi2SetBoolean(c, &VR_FORCING, 1, &1),
            "fmi2SetString" => fmi2SetString(c, null(), 0, null()),
            "fmi2GetFMUstate" => {
                let s = fmi2GetFMUstate(c, &mut handle);
                fmi2FreeFMUstate(c, &mut handle);
                s
            }
            "fmi2SetFMUstate" => fmi2SetFMUstate(c, donor.state),
            "fmi2FreeFMUstate" => fmi2FreeFMUstate(c, &mut handle),
            "fmi2SerializedFMUstateSize" => fmi2SerializedFMUstateSize(c, donor.state, &mut size),
            "fmi2SerializeFMUstate" => {
                fmi2SerializeFMUstate(c, donor.state, scratch.as_mut_ptr().cast(), scratch.len())
            }
            "fmi2DeSerializeFMUstate" => {
                let s = fmi2DeSerializeFMUstate(c, donor.bytes.as_ptr().cast(), donor.bytes.len(), &mut handle);
                fmi2FreeFMUstate(c, &mut handle);
                s
            }
            "fmi2GetDirectionalDerivative" => fmi2GetDirectionalDerivative(c, &VR_X, 1, &VR_F, 1, &1.0, &mut real),
            "fmi2SetRealInputDerivatives" => fmi2SetRealInputDerivatives(c, null(), 0, null(), null()),
            "fmi2GetRealOutputDerivatives" => fmi2GetRealOutputDerivatives(c, null(), 0, null(), null_mut()),
            "fmi2DoStep" => fmi2DoStep(c, 0.0, 0.1, 0),
            "fmi2CancelStep" => fmi2CancelStep(c),
            "fmi2GetStatus" => fmi2GetStatus(c, FMI2_DO_STEP_STATUS, &mut status),
            "fmi2GetRealStatus" => fmi2GetRealStatus(c, FMI2_LAST_SUCCESSFUL_TIME, &mut real),
            "fmi2GetIntegerStatus" => fmi2GetIntegerStatus(c, FMI2_DO_STEP_STATUS, &mut int),
            "fmi2GetBooleanStatus" => fmi2GetBooleanStatus(c, FMI2_TERMINATED, &mut int),
            "fmi2GetStringStatus" => fmi2GetStringStatus(c, FMI2_DO_STEP_STATUS, &mut string),
            other => panic!("unknown function {other}"),
        }
    }
}

const FUNCTIONS: [&str; 30] = [
    "fmi2SetDebugLogging",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

#[test]
fn every_function_in_every_state() {
    let host = Host::new();
    let donor_fmu = host.fmu("donor");
    donor_fmu.init();
    let state = donor_fmu.get_state();
    let bytes = donor_fmu.serialize(state);
    donor_fmu.free_state(state);
    let mut failures = Vec::new();
    for func in FUNCTIONS {
        for s in ALL {
            let fmu = host.fmu("under-test");
            let donor = Donor { state: fmu.get_state(), bytes: bytes.clone() };
            drive(&fmu, s);
            host.clear();
            let status = call(func, &fmu, &donor);
            let refused = host.records().iter().any(|r| r.text.starts_with(&format!("{func}: illegal call sequence")));
            let expected = allowed(func).contains(&s);
            let ok = if expected {
                !refused && (status != Status::Error || ALWAYS_ERROR.contains(&func))
            } else {
                refused && status == Status::Error
            };
            if !ok {
                failures.push(format!("{func} in {s:?}: allowed={expected}, status={status:?}, refused={refused}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn an_illegal_call_does_not_change_the_state() {
    let host = Host::new();
    let fmu = host.fmu("keeps");
    fmu.init();
    assert_eq!(fmu.enter(), Status::Error);
    assert_eq!(fmu.step(0.0, 0.1), Status::Ok);
}

#[test]
fn null_component_is_an_error_everywhere() {
    let c = null_mut();
    let mut v = 0.0;
    let mut size = 0;
    unsafe {
        assert_eq!(fmi2SetDebugLogging(c, 1, 0, null()), Status::Error);
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Status::Error);
        assert_eq!(fmi2EnterInitializationMode(c), Status::Error);
        assert_eq!(fmi2ExitInitializationMode(c), Status::Error);
        assert_eq!(fmi2Terminate(c), Status::Error);
        assert_eq!(fmi2Reset(c), Status::Error);
        assert_eq!(fmi2GetReal(c, &VR_X, 1, &mut v), Status::Error);
        assert_eq!(fmi2SetReal(c, &VR_F, 1, &v), Status::Error);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 0), Status::Error);
        assert_eq!(fmi2SerializedFMUstateSize(c, null_mut(), &mut size), Status::Error);
        assert_eq!(fmi2GetRealStatus(c, FMI2_LAST_SUCCESSFUL_TIME, &mut v), Status::Error);
        fmi2FreeInstance(c);
    }
}
