//! fmi2DoStep: accuracy against the closed form, communication-point checks, discard,
//! terminate, errors, panics, reset, and independent instances.

use std::ffi::c_int;

use fmi_slave::abi::{FMI2_LAST_SUCCESSFUL_TIME, FMI2_TERMINATED};
use fmi_slave::Status;

use crate::host::{Fmu, Host};
use crate::spring::*;
use crate::*;

/// Closed-form (x, v) of `m x'' + c x' + k x = f`, underdamped, from (x0, v0) at t = 0.
fn closed_form(m: f64, c: f64, k: f64, f: f64, x0: f64, v0: f64, t: f64) -> (f64, f64) {
    let omega0 = (k / m).sqrt();
    let sigma = c / (2.0 * m);
    let omega_d = (omega0 * omega0 - sigma * sigma).sqrt();
    let y0 = x0 - f / k;
    let (s, co, e) = ((omega_d * t).sin(), (omega_d * t).cos(), (-sigma * t).exp());
    let y = e * (y0 * co + (v0 + sigma * y0) / omega_d * s);
    let v = e * (v0 * co - (sigma * v0 + omega0 * omega0 * y0) / omega_d * s);
    (y + f / k, v)
}

fn check_against_closed_form(force: f64, forcing: bool) {
    let host = Host::new();
    let fmu = host.fmu("exact");
    assert_eq!(fmu.set_real(VR_F, force), Status::Ok);
    assert_eq!(fmu.set_real(VR_X0, 0.3), Status::Ok);
    assert_eq!(fmu.set_real(VR_V0, -0.7), Status::Ok);
    assert_eq!(fmu.set_boolean(VR_FORCING, forcing), Status::Ok);
    fmu.init();
    let effective = if forcing { force } else { 0.0 };
    let steps = [0.01, 0.023, 0.005, 0.1, 0.0371];
    let mut t = 0.0;
    let mut worst: f64 = 0.0;
    for i in 0..300 {
        let h = steps[i % steps.len()];
        assert_eq!(fmu.step(t, h), Status::Ok);
        t += h;
        let (x, v) = closed_form(1.0, 0.4, 4.0, effective, 0.3, -0.7, t);
        worst = worst.max((fmu.real(VR_X) - x).abs()).max((fmu.real(VR_V) - v).abs());
    }
    assert!(t > 10.0);
    assert!(worst < 1e-11, "largest deviation from the closed form: {worst:e}");
}

#[test]
fn free_motion_matches_the_closed_form_with_variable_steps() {
    check_against_closed_form(0.0, true);
}

#[test]
fn forced_motion_matches_the_closed_form() {
    check_against_closed_form(2.0, true);
}

#[test]
fn disabled_forcing_ignores_the_input() {
    check_against_closed_form(2.0, false);
}

#[test]
fn communication_point_must_continue_the_last_one() {
    let host = Host::new();
    let fmu = host.fmu("points");
    fmu.init();
    assert_eq!(fmu.step(0.5, 0.1), Status::Error);
    assert!(host.logged("currentCommunicationPoint 0.5 does not continue the last communication point 0"));
    assert_eq!(fmu.step(1e-12, 0.1), Status::Ok, "within the 1e-9 tolerance");
    assert_eq!(fmu.step(0.1 + 2e-9, 0.1), Status::Error, "beyond the tolerance");
    assert_eq!(fmu.step(0.1, 0.1), Status::Ok);
}

#[test]
fn step_size_must_be_positive_and_finite() {
    let host = Host::new();
    let fmu = host.fmu("sizes");
    fmu.init();
    for h in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        assert_eq!(fmu.step(0.0, h), Status::Error, "{h}");
    }
    assert!(host.logged("communicationStepSize NaN must be positive and finite"));
    assert_eq!(fmu.step(0.0, 0.1), Status::Ok, "the instance is still usable");
}

#[test]
fn step_beyond_the_model_limit_is_refused_and_the_instance_goes_on() {
    let host = Host::new();
    let fmu = host.fmu("limit");
    fmu.init();
    let x_before = fmu.real(spring::VR_X);
    assert_eq!(fmu.step(0.0, 2.0 * spring::MAX_STEP), Status::Error);
    assert!(host.logged("communicationStepSize 2000 s exceeds this model's limit of 1000 s per fmi2DoStep"), "{:?}", host.records());
    assert_eq!(fmu.real(spring::VR_X), x_before, "nothing was computed");
    assert_eq!(fmu.step(0.0, spring::MAX_STEP), Status::Ok, "the limit itself is allowed, from the same point");
}

#[test]
fn a_discard_is_logged_with_debug_logging_off() {
    let host = Host::new();
    let fmu = host.fmu("discard-logged");
    fmu.init();
    assert_eq!(fmu.set_integer(VR_FAULT, FAULT_DISCARD), Status::Ok);
    assert_eq!(fmu.step(0.0, 0.25), Status::Discard);
    let r = host.records().pop().expect("the discard is logged although logging is off");
    assert_eq!((r.category.as_str(), r.status), ("logStatusDiscard", Status::Discard as i32));
    assert!(r.text.contains("step discarded at t = 0: fault input asks to discard"), "{r:?}");
}

#[test]
fn start_time_of_setup_experiment_is_the_first_point() {
    let host = Host::new();
    let fmu = host.fmu("start");
    assert_eq!(unsafe { fmi2SetupExperiment(fmu.c, 1, 1e-6, 2.0, 1, 3.0) }, Status::Ok);
    assert_eq!(fmu.enter(), Status::Ok);
    assert_eq!(fmu.exit(), Status::Ok);
    assert_eq!(fmu.step(0.0, 0.1), Status::Error);
    assert_eq!(fmu.step(2.0, 0.1), Status::Ok);
}

#[test]
fn setup_experiment_rejects_a_stop_before_the_start() {
    let host = Host::new();
    let fmu = host.fmu("stop");
    assert_eq!(unsafe { fmi2SetupExperiment(fmu.c, 0, 0.0, 2.0, 1, 1.0) }, Status::Error);
    assert!(host.logged("stopTime 1 must be finite and >= startTime 2"));
}

fn real_status(fmu: &Fmu<'_>) -> f64 {
    let mut t = f64::NAN;
    assert_eq!(unsafe { fmi2GetRealStatus(fmu.c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) }, Status::Ok);
    t
}

fn terminated(fmu: &Fmu<'_>) -> bool {
    let mut b: c_int = -1;
    assert_eq!(unsafe { fmi2GetBooleanStatus(fmu.c, FMI2_TERMINATED, &mut b) }, Status::Ok);
    b != 0
}

#[test]
fn discard_reports_the_last_successful_time() {
    let host = Host::new();
    let fmu = host.fmu("discard");
    fmu.init();
    let (_, t) = fmu.run(0.0, 3, &[0.25]);
    assert_eq!(fmu.set_integer(VR_FAULT, FAULT_DISCARD), Status::Ok);
    assert_eq!(fmu.step(t, 0.25), Status::Discard);
    assert_eq!(real_status(&fmu), 0.75);
    assert!(!terminated(&fmu));
    assert_eq!(fmu.step(t, 0.25), Status::Error, "no step after a discard");
    assert_eq!(unsafe { fmi2Terminate(fmu.c) }, Status::Ok);
}

#[test]
fn terminate_request_is_reported() {
    let host = Host::new();
    let fmu = host.fmu("terminate");
    fmu.init();
    let discard = [c"logStatusDiscard".as_ptr()];
    assert_eq!(unsafe { fmi2SetDebugLogging(fmu.c, 1, 1, discard.as_ptr()) }, Status::Ok);
    assert_eq!(fmu.set_integer(VR_FAULT, FAULT_TERMINATE), Status::Ok);
    assert_eq!(fmu.step(0.0, 0.1), Status::Discard);
    assert!(terminated(&fmu));
    assert_eq!(real_status(&fmu), 0.0);
    let r = host.records().pop().expect("the discard is logged");
    assert_eq!((r.category.as_str(), r.status), ("logStatusDiscard", Status::Discard as i32));
    assert!(r.text.contains("the model asks to terminate at t = 0: fault input asks to stop"), "{r:?}");
}

#[test]
fn rollback_after_discard_continues_as_if_nothing_happened() {
    let host = Host::new();
    let fmu = host.fmu("rollback");
    let reference = host.fmu("reference");
    fmu.init();
    reference.init();
    let (_, t) = fmu.run(0.0, 5, &[0.1]);
    reference.run(0.0, 5, &[0.1]);
    let saved = fmu.get_state();
    assert_eq!(fmu.set_integer(VR_FAULT, FAULT_DISCARD), Status::Ok);
    assert_eq!(fmu.step(t, 0.1), Status::Discard);
    assert_eq!(fmu.set_state(saved), Status::Ok);
    assert_eq!(fmu.run(t, 20, &[0.1]), reference.run(t, 20, &[0.1]));
    fmu.free_state(saved);
}

#[test]
fn model_error_enters_the_error_state() {
    let host = Host::new();
    let fmu = host.fmu("error");
    fmu.init();
    assert_eq!(fmu.set_integer(VR_FAULT, FAULT_ERROR), Status::Ok);
    assert_eq!(fmu.step(0.0, 0.1), Status::Error);
    assert!(host.logged("fmi2DoStep: fault input asks for an error"));
    assert_eq!(fmu.real(VR_X), 1.0, "values can still be read");
    assert_eq!(fmu.step(0.0, 0.1), Status::Error);
    assert_eq!(unsafe { fmi2Reset(fmu.c) }, Status::Ok);
    fmu.init();
    assert_eq!(fmu.step(0.0, 0.1), Status::Ok);
}

#[test]
fn fatal_error_allows_only_free() {
    let host = Host::new();
    let fmu = host.fmu("fatal");
    fmu.init();
    assert_eq!(fmu.set_integer(VR_FAULT, FAULT_FATAL), Status::Ok);
    assert_eq!(fmu.step(0.0, 0.1), Status::Fatal);
    assert!(host.records().iter().any(|r| r.status == Status::Fatal as i32 && r.category == "logStatusFatal"));
    assert_eq!(unsafe { fmi2Reset(fmu.c) }, Status::Error);
    let mut x = 0.0;
    assert_eq!(unsafe { fmi2GetReal(fmu.c, &VR_X, 1, &mut x) }, Status::Error);
}

#[test]
fn a_panic_in_the_model_is_an_error_not_an_abort() {
    let host = Host::new();
    let fmu = host.fmu("panic");
    fmu.init();
    assert_eq!(fmu.set_integer(VR_FAULT, FAULT_PANIC), Status::Ok);
    assert_eq!(fmu.step(0.0, 0.1), Status::Error);
    assert!(host.logged("fmi2DoStep: the model panicked: fixture panic at t = 0"), "{:?}", host.records());
    assert_eq!(fmu.step(0.0, 0.1), Status::Error, "the instance is in the error state");
    assert!(host.logged("illegal call sequence: not allowed in state Error"));
    assert_eq!(unsafe { fmi2Reset(fmu.c) }, Status::Ok);
    fmu.init();
    assert_eq!(fmu.step(0.0, 0.1), Status::Ok);
}

fn configured_run(fmu: &Fmu<'_>, damping: f64, force: f64, n: usize) -> Vec<[u64; 3]> {
    assert_eq!(fmu.set_real(VR_C, damping), Status::Ok);
    assert_eq!(fmu.set_real(VR_F, force), Status::Ok);
    fmu.init();
    fmu.run(0.0, n, &[0.01, 0.02]).0
}

#[test]
fn reset_then_rerun_gives_identical_outputs() {
    let host = Host::new();
    let fmu = host.fmu("reset");
    let first = configured_run(&fmu, 0.9, 1.5, 200);
    assert_eq!(unsafe { fmi2Reset(fmu.c) }, Status::Ok);
    fmu.init();
    assert_eq!(fmu.real(VR_C), 0.4, "start value back");
    assert_eq!(fmu.real(VR_F), 0.0, "start value back");
    assert_eq!(fmu.integer(VR_STEPS), 0);
    assert_eq!(unsafe { fmi2Reset(fmu.c) }, Status::Ok);
    let second = configured_run(&fmu, 0.9, 1.5, 200);
    assert_eq!(first, second);
}

#[test]
fn two_instances_stepped_alternately_match_each_alone() {
    let host = Host::new();
    let alone_a = configured_run(&host.fmu("a"), 0.4, 0.0, 300);
    let alone_b = configured_run(&host.fmu("b"), 1.0, 3.0, 300);
    assert_ne!(alone_a, alone_b);
    let a = host.fmu("a2");
    let b = host.fmu("b2");
    for (fmu, c, f) in [(&a, 0.4, 0.0), (&b, 1.0, 3.0)] {
        assert_eq!(fmu.set_real(VR_C, c), Status::Ok);
        assert_eq!(fmu.set_real(VR_F, f), Status::Ok);
        fmu.init();
    }
    let (mut ta, mut tb) = (Vec::new(), Vec::new());
    let mut t = 0.0;
    for i in 0..300 {
        let h = [0.01, 0.02][i % 2];
        ta.extend(a.run(t, 1, &[h]).0);
        tb.extend(b.run(t, 1, &[h]).0);
        t += h;
    }
    assert_eq!(ta, alone_a);
    assert_eq!(tb, alone_b);
}

#[test]
fn two_instances_in_two_threads_match_each_alone() {
    let host = Host::new();
    let alone_a = configured_run(&host.fmu("a"), 0.4, 0.0, 2000);
    let alone_b = configured_run(&host.fmu("b"), 1.0, 3.0, 2000);
    let threaded = |c: f64, f: f64| {
        move || {
            let host = Host::new();
            let fmu = host.fmu("thread");
            configured_run(&fmu, c, f, 2000)
        }
    };
    let (ra, rb) = std::thread::scope(|s| {
        let ha = s.spawn(threaded(0.4, 0.0));
        let hb = s.spawn(threaded(1.0, 3.0));
        (ha.join(), hb.join())
    });
    assert_eq!(ra.expect("thread a"), alone_a);
    assert_eq!(rb.expect("thread b"), alone_b);
}
