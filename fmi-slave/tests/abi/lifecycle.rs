//! fmi2Instantiate checks, resource URIs, GUID, version functions and logging.

use std::ffi::{c_char, CStr, CString};
use std::ptr::{null, null_mut};

use fmi_slave::abi::{CallbackFunctions, FMI2_CO_SIMULATION, FMI2_MODEL_EXCHANGE};
use fmi_slave::Status;

use crate::host::{Host, RESOURCE_BYTES};
use crate::spring::{self, VR_F};
use crate::*;

fn instantiate_fails(host: &Host, name: &CStr, fmu_type: i32, guid: &CStr, uri: &CStr, expect: &str) {
    host.clear();
    let c = host.instantiate_with(name, fmu_type, guid, uri, 0);
    assert!(c.is_null(), "instantiate must fail ({expect})");
    let records = host.records();
    assert!(records.iter().any(|r| r.text.contains(expect) && r.status == Status::Error as i32), "{expect}: {records:?}");
}

#[test]
fn version_and_platform() {
    assert_eq!(unsafe { CStr::from_ptr(fmi2GetVersion()) }, c"2.0");
    assert_eq!(unsafe { CStr::from_ptr(fmi2GetTypesPlatform()) }, c"default");
}

#[test]
fn guid_is_derived_from_the_resource_bytes() {
    let other = spring::description(b"another machine").guid;
    assert_ne!(other.as_bytes(), Host::new().guid.as_bytes());
    assert_eq!(spring::description(RESOURCE_BYTES).guid.as_bytes(), Host::new().guid.as_bytes());
}

#[test]
fn guid_mismatch_is_rejected() {
    let host = Host::new();
    let other = CString::new(spring::description(b"another machine").guid).expect("guid");
    instantiate_fails(&host, c"a", FMI2_CO_SIMULATION, &other, &host.uri(), "GUID mismatch");
}

#[test]
fn the_guid_is_checked_before_the_model_is_built() {
    let host = Host::with_resources("unbuildable", "resources", spring::UNBUILDABLE);
    let foreign = CString::new(spring::description(b"another machine").guid).expect("guid");
    instantiate_fails(&host, c"a", FMI2_CO_SIMULATION, &foreign, &host.uri(), "GUID mismatch");
    instantiate_fails(&host, c"a", FMI2_CO_SIMULATION, &host.guid, &host.uri(), "cannot be built");
}

#[test]
fn model_exchange_is_rejected() {
    let host = Host::new();
    instantiate_fails(&host, c"a", FMI2_MODEL_EXCHANGE, &host.guid, &host.uri(), "fmi2ModelExchange");
}

#[test]
fn empty_instance_name_is_rejected() {
    let host = Host::new();
    instantiate_fails(&host, c"", FMI2_CO_SIMULATION, &host.guid, &host.uri(), "instanceName");
}

#[test]
fn other_uri_schemes_are_rejected() {
    let host = Host::new();
    instantiate_fails(&host, c"a", FMI2_CO_SIMULATION, &host.guid, c"http://example.org/resources", "scheme 'http'");
}

#[test]
fn missing_resources_name_the_path() {
    let host = Host::new();
    instantiate_fails(&host, c"a", FMI2_CO_SIMULATION, &host.guid, c"file:///nonexistent/dir", "/nonexistent/dir/spring.txt");
}

#[test]
fn null_arguments_give_null_without_crashing() {
    let host = Host::new();
    let uri = host.uri();
    let ok = |name: *const c_char, guid: *const c_char, uri: *const c_char, cb: *const CallbackFunctions| unsafe {
        fmi2Instantiate(name, FMI2_CO_SIMULATION, guid, uri, cb, 0, 0)
    };
    assert!(ok(c"a".as_ptr(), host.guid.as_ptr(), uri.as_ptr(), null()).is_null());
    let no_logger = CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: null_mut(),
    };
    assert!(ok(c"a".as_ptr(), host.guid.as_ptr(), uri.as_ptr(), &no_logger).is_null());
    assert!(ok(null(), host.guid.as_ptr(), uri.as_ptr(), host.callbacks()).is_null());
    assert!(ok(c"a".as_ptr(), null(), uri.as_ptr(), host.callbacks()).is_null());
    assert!(ok(c"a".as_ptr(), host.guid.as_ptr(), null(), host.callbacks()).is_null());
    assert!(host.logged("fmuGUID is a null pointer"));
    assert!(host.logged("fmuResourceLocation is a null pointer"));
}

#[test]
fn resource_folder_with_a_space_in_every_uri_form() {
    let host = Host::with_resources("space", "my resources", RESOURCE_BYTES);
    let path = host.resources.to_str().expect("utf-8 path").to_owned();
    let encoded = crate::host::encode(&host.resources);
    assert!(encoded.contains("%20"));
    for uri in [
        format!("file://{encoded}"),
        format!("file://{encoded}/"),
        format!("file:{encoded}"),
        format!("file://localhost{encoded}"),
        format!("file://{path}"),
    ] {
        let c_uri = CString::new(uri.clone()).expect("uri");
        let c = host.instantiate_with(c"a", FMI2_CO_SIMULATION, &host.guid, &c_uri, 0);
        assert!(!c.is_null(), "{uri}: {:?}", host.records());
        unsafe { fmi2FreeInstance(c) };
    }
}

#[test]
fn logger_gets_percent_s_and_the_text_as_argument() {
    let host = Host::new();
    let fmu = host.fmu("inst %d");
    let bad = [c"no%s%n".as_ptr()];
    assert_eq!(unsafe { fmi2SetDebugLogging(fmu.c, 1, 1, bad.as_ptr()) }, Status::Error);
    let r = host.records().pop().expect("a record");
    assert_eq!(r.format, "%s");
    assert!(r.text.contains("unknown log category 'no%s%n'"), "{r:?}");
    assert_eq!(r.instance, "inst %d");
    assert_eq!(r.category, "logStatusError");
    assert_eq!(r.status, Status::Error as i32);
}

#[test]
fn errors_are_logged_with_debug_logging_off() {
    let host = Host::new();
    let fmu = host.fmu("quiet");
    assert_eq!(fmu.step(0.0, 0.1), Status::Error);
    assert!(host.logged("fmi2DoStep: illegal call sequence"));
}

#[test]
fn events_are_logged_only_when_switched_on() {
    let host = Host::new();
    let fmu = host.fmu("events");
    fmu.init();
    assert!(!host.records().iter().any(|r| r.category == "logEvents"));
    let cats = [c"logEvents".as_ptr()];
    assert_eq!(unsafe { fmi2SetDebugLogging(fmu.c, 1, 1, cats.as_ptr()) }, Status::Ok);
    assert_eq!(unsafe { fmi2Terminate(fmu.c) }, Status::Ok);
    assert!(host.records().iter().any(|r| r.category == "logEvents" && r.text.contains("terminated")));
}

#[test]
fn model_categories_are_switched_too() {
    let host = Host::new();
    let fmu = host.fmu("model-cat");
    fmu.init();
    assert_eq!(fmu.step(0.0, 0.1), Status::Ok);
    assert!(!host.records().iter().any(|r| r.category == "logSpringSteps"));
    assert_eq!(unsafe { fmi2SetDebugLogging(fmu.c, 1, 0, null()) }, Status::Ok);
    assert_eq!(fmu.step(0.1, 0.1), Status::Ok);
    assert!(host.records().iter().any(|r| r.category == "logSpringSteps" && r.text.contains("stepped 0.1")));
    assert_eq!(unsafe { fmi2SetDebugLogging(fmu.c, 0, 0, null()) }, Status::Ok);
    host.clear();
    assert_eq!(fmu.step(0.2, 0.1), Status::Ok);
    assert!(host.records().is_empty());
    let all = [c"logAll".as_ptr()];
    assert_eq!(unsafe { fmi2SetDebugLogging(fmu.c, 1, 1, all.as_ptr()) }, Status::Ok);
    assert_eq!(fmu.step(0.3, 0.1), Status::Ok);
    assert!(host.records().iter().any(|r| r.category == "logSpringSteps"));
}

#[test]
fn set_debug_logging_rejects_null_category_pointers() {
    let host = Host::new();
    let fmu = host.fmu("nullcat");
    assert_eq!(unsafe { fmi2SetDebugLogging(fmu.c, 1, 2, null()) }, Status::Error);
    let cats = [c"logEvents".as_ptr(), null()];
    assert_eq!(unsafe { fmi2SetDebugLogging(fmu.c, 1, 2, cats.as_ptr()) }, Status::Error);
    assert!(host.logged("null pointer"));
}

#[test]
fn instance_logs_with_its_name_and_environment() {
    let host = Host::new();
    let fmu = host.fmu("first");
    let _second = host.fmu("second");
    assert_eq!(fmu.set_real(VR_F, f64::NAN), Status::Error);
    let r = host.records().pop().expect("record");
    assert_eq!(r.instance, "first");
    assert!(r.text.contains("variable 'F'"), "{r:?}");
}
