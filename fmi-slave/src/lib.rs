//! The FMI 2.0 Co-Simulation C ABI, written once and generic over a small model trait.
//!
//! A concrete FMU implements [`CoSimModel`] and invokes [`export_fmi2!`] once in its
//! cdylib; the macro emits every `fmi2...` symbol as a one-line forwarder to [`abi`], which
//! owns the instance ([`Instance`]), the state machine ([`state`]), argument and variable
//! checks ([`variables`]), logging ([`logging`]), FMU states ([`bytes`] for the encoding)
//! and the resource URI ([`uri`]). There is no global or static mutable state: instances
//! are independent and may run in different threads.
//!
//! A panic inside the model is caught at the ABI boundary (the FMU crate must be built with
//! `panic = "unwind"`, the workspace default).

pub mod abi;
pub mod bytes;
mod export;
mod instance;
pub mod logging;
mod model;
mod panics;
mod snapshot;
pub mod state;
pub mod types;
pub mod uri;
pub mod variables;

pub use instance::{communication_point_tolerance, latest_resolved_time, Instance};
pub use logging::LogSink;
pub use model::{CoSimModel, Refused, StepOutcome};
pub use model_description;
pub use model_description::guid;
pub use types::Status;
