//! An in-process FMI master for the hardening tests: the two FMUs' models driven through
//! `fmi_slave::abi`, the functions their exported `extern "C"` symbols forward to one for one,
//! with a logger that records every message.

#![allow(dead_code)] // each test binary uses a part

use std::ffi::{c_char, c_void, CStr, CString};
use std::path::PathBuf;
use std::ptr::null_mut;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use fmi_slave::abi::{self, fmi2Component, fmi2FMUstate, fmi2String, CallbackFunctions, Logger, FMI2_CO_SIMULATION};
use fmi_slave::{CoSimModel, Status};

/// One logger call: status and text.
pub type Record = (Status, String);

/// The logger: the FMU passes exactly one vararg, the text for "%s"; stable Rust cannot define a
/// C-variadic function, and on x86-64 and AArch64 Linux that vararg arrives like a named pointer.
unsafe extern "C" fn record(env: *mut c_void, _name: fmi2String, status: Status, _category: fmi2String, _format: fmi2String, text: *const c_char) {
    let log = unsafe { &*(env as *const Mutex<Vec<Record>>) };
    let text = unsafe { CStr::from_ptr(text) }.to_string_lossy().into_owned();
    if let Ok(mut v) = log.lock() {
        v.push((status, text));
    }
}

type PlainLogger = unsafe extern "C" fn(*mut c_void, fmi2String, Status, fmi2String, fmi2String, *const c_char);

static NEXT_DIR: AtomicUsize = AtomicUsize::new(0);

/// An unzipped FMU's folder with `resources/machine.toml`, removed on drop.
pub struct Resources {
    dir: PathBuf,
    pub uri: CString,
}

impl Resources {
    pub fn new(machine_toml: &[u8]) -> Resources {
        let n = NEXT_DIR.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("rotoramb-hardening-{}-{n}", std::process::id()));
        let resources = dir.join("resources");
        std::fs::create_dir_all(&resources).expect("resources folder");
        std::fs::write(resources.join(machine::RESOURCE_FILE), machine_toml).expect("machine file");
        let uri = CString::new(format!("file://{}", resources.display())).expect("uri");
        Resources { dir, uri }
    }
}

impl Drop for Resources {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// A master's view of one instance of the model `M`.
pub struct Master<M: CoSimModel> {
    pub c: fmi2Component,
    log: Box<Mutex<Vec<Record>>>,
    callbacks: Box<CallbackFunctions>,
    pub resources: Resources,
    _model: std::marker::PhantomData<M>,
}

impl<M: CoSimModel> Master<M> {
    /// An instance of the machine file's FMU, with the GUID `guid`; `c` is null if refused.
    pub fn with_guid(machine_toml: &[u8], guid: &str) -> Master<M> {
        let log: Box<Mutex<Vec<Record>>> = Box::default();
        let callbacks = Box::new(CallbackFunctions {
            logger: Some(unsafe { std::mem::transmute::<PlainLogger, Logger>(record) }),
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: &*log as *const Mutex<Vec<Record>> as *mut c_void,
        });
        let resources = Resources::new(machine_toml);
        let guid = CString::new(guid).expect("guid");
        let c = unsafe { abi::instantiate::<M>(c"hardening".as_ptr(), FMI2_CO_SIMULATION, guid.as_ptr(), resources.uri.as_ptr(), &*callbacks, 0, 0) };
        Master { c, log, callbacks, resources, _model: std::marker::PhantomData }
    }

    /// The messages logged so far.
    pub fn records(&self) -> Vec<Record> {
        self.log.lock().map(|v| v.clone()).unwrap_or_default()
    }

    /// Whether a logged message contains `needle`.
    pub fn logged(&self, needle: &str) -> bool {
        self.records().iter().any(|(_, text)| text.contains(needle))
    }

    pub fn clear(&self) {
        if let Ok(mut v) = self.log.lock() {
            v.clear();
        }
    }

    /// Switches every log category on (fmi2SetDebugLogging with no categories).
    pub fn log_all(&self) {
        assert_eq!(unsafe { abi::set_debug_logging::<M>(self.c, 1, 0, std::ptr::null()) }, Status::Ok);
    }

    pub fn setup(&self, start: f64) -> Status {
        unsafe { abi::setup_experiment::<M>(self.c, 0, 0.0, start, 0, 0.0) }
    }

    pub fn enter(&self) -> Status {
        unsafe { abi::enter_initialization_mode::<M>(self.c) }
    }

    pub fn exit(&self) -> Status {
        unsafe { abi::exit_initialization_mode::<M>(self.c) }
    }

    /// Setup at `start`, enter and exit, each asserted OK.
    pub fn init(&self, start: f64) {
        assert_eq!(self.setup(start), Status::Ok, "{:?}", self.records());
        assert_eq!(self.enter(), Status::Ok, "{:?}", self.records());
        assert_eq!(self.exit(), Status::Ok, "{:?}", self.records());
    }

    pub fn reset(&self) -> Status {
        unsafe { abi::reset::<M>(self.c) }
    }

    pub fn step(&self, t: f64, h: f64) -> Status {
        unsafe { abi::do_step::<M>(self.c, t, h, 0) }
    }

    pub fn set_real(&self, vr: u32, value: f64) -> Status {
        unsafe { abi::set_real::<M>(self.c, &vr, 1, &value) }
    }

    pub fn get_real(&self, vr: u32) -> (Status, f64) {
        let mut v = f64::NAN;
        let status = unsafe { abi::get_real::<M>(self.c, &vr, 1, &mut v) };
        (status, v)
    }

    pub fn real(&self, vr: u32) -> f64 {
        let (status, v) = self.get_real(vr);
        assert_eq!(status, Status::Ok, "{:?}", self.records());
        v
    }

    pub fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = null_mut();
        assert_eq!(unsafe { abi::get_fmu_state::<M>(self.c, &mut s) }, Status::Ok);
        s
    }

    pub fn set_state(&self, s: fmi2FMUstate) -> Status {
        unsafe { abi::set_fmu_state::<M>(self.c, s) }
    }

    pub fn free_state(&self, mut s: fmi2FMUstate) {
        assert_eq!(unsafe { abi::free_fmu_state::<M>(self.c, &mut s) }, Status::Ok);
    }

    pub fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        assert_eq!(unsafe { abi::serialized_fmu_state_size::<M>(self.c, s, &mut size) }, Status::Ok);
        let mut bytes = vec![0u8; size];
        assert_eq!(unsafe { abi::serialize_fmu_state::<M>(self.c, s, bytes.as_mut_ptr().cast(), size) }, Status::Ok);
        bytes
    }

    /// The current state's serialized bytes.
    pub fn state_bytes(&self) -> Vec<u8> {
        let s = self.get_state();
        let bytes = self.serialize(s);
        self.free_state(s);
        bytes
    }

    pub fn deserialize(&self, bytes: &[u8]) -> (Status, fmi2FMUstate) {
        let mut s: fmi2FMUstate = null_mut();
        let status = unsafe { abi::de_serialize_fmu_state::<M>(self.c, bytes.as_ptr().cast(), bytes.len(), &mut s) };
        (status, s)
    }

    /// Deserializes and sets `bytes`: the status of the first call that refused, or of the set.
    pub fn restore(&self, bytes: &[u8]) -> Status {
        let (status, handle) = self.deserialize(bytes);
        if status != Status::Ok {
            return status;
        }
        let set = self.set_state(handle);
        self.free_state(handle);
        set
    }
}

impl<M: CoSimModel> Drop for Master<M> {
    fn drop(&mut self) {
        unsafe { abi::free_instance::<M>(self.c) };
    }
}

/// The value reference of the variable `name` of the model description `md`.
pub fn vr(md: &fmi_slave::model_description::ModelDescription, name: &str) -> u32 {
    md.variables.iter().find(|v| v.name == name).unwrap_or_else(|| panic!("no variable {name}")).value_reference
}

/// Where the body of a serialized state starts: after magic, format version and checksum.
pub const BODY: usize = 8 + 4 + 32;

/// Writes the checksum of edited bytes, as a forger would.
pub fn reseal(bytes: &mut [u8]) {
    let sum = fmi_slave::model_description::checksum(&bytes[BODY..]);
    bytes[BODY - 32..BODY].copy_from_slice(&sum);
}

/// The position of the last occurrence of `value`'s bytes in `bytes`.
pub fn last_position(bytes: &[u8], value: f64) -> usize {
    let pattern = value.to_le_bytes();
    bytes.windows(8).rposition(|w| w == pattern).unwrap_or_else(|| panic!("{value} is not in the state"))
}

/// `bytes` with the last occurrence of `value` replaced by `forged`, resealed.
pub fn forged(bytes: &[u8], value: f64, forged: f64) -> Vec<u8> {
    let at = last_position(bytes, value);
    let mut out = bytes.to_vec();
    out[at..at + 8].copy_from_slice(&forged.to_le_bytes());
    reseal(&mut out);
    out
}
