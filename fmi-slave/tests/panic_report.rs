//! A panic inside an fmi2 call reaches the master's logger with its location, and not the
//! process's panic hook (the standard one prints to stderr); a panic of the host still does.
//! Its own test binary, so that the hook it installs is the one the FMU's first call finds.

#![allow(dead_code)] // the shared fixture and host have more than this test uses

#[path = "abi/host.rs"]
mod host;
#[path = "abi/spring.rs"]
mod spring;

use std::sync::atomic::{AtomicUsize, Ordering};

use fmi_slave::Status;

fmi_slave::export_fmi2!(crate::spring::Spring);

static HOOK_CALLS: AtomicUsize = AtomicUsize::new(0);

#[test]
fn a_panic_inside_a_call_is_logged_and_not_printed() {
    std::panic::set_hook(Box::new(|_| {
        HOOK_CALLS.fetch_add(1, Ordering::SeqCst);
    }));
    let host = host::Host::new();
    let fmu = host.fmu("panics");
    fmu.init();
    assert_eq!(fmu.set_integer(spring::VR_FAULT, spring::FAULT_PANIC), Status::Ok);
    assert_eq!(fmu.step(0.0, 0.01), Status::Error);
    assert!(host.logged("the model panicked: fixture panic at t = 0 (at fmi-slave/tests/abi/spring.rs:"), "{:?}", host.records());
    assert_eq!(HOOK_CALLS.load(Ordering::SeqCst), 0, "the panic inside the call did not reach the hook");
    let outside = std::panic::catch_unwind(|| panic!("a panic of the host"));
    assert!(outside.is_err());
    assert_eq!(HOOK_CALLS.load(Ordering::SeqCst), 1, "the host's own panic still reaches its hook");
}
