//! AMB controller FMU: the digital controller of a flexible rotor on active magnetic bearings.
//!
//! - [`config`]: the controller settings ([`config::ControllerConfig`]), validated.
//! - [`controller`]: one channel per AMB axis: sampling at t0 + k T2, the paper's PID in its
//!   difference form (one-sample delay) or force-law control (19)-(22), clamps, anti-windup,
//!   faults; state save/restore. The sign convention shared with the rotor FMU is in
//!   [`controller`].
//! - [`analysis`]: z-domain stability of a rigid axis under the sampled PID (Figure 4 of the paper).
//! - [`fmu`]: the FMI 2.0 Co-Simulation model on `fmi-slave` (variable table, get/set, do_step).
//! - [`from_machine`]: the controller settings of a machine file.
//!
//! The shared library itself is the crate in `export/` (it only invokes `export_fmi2!`), so that
//! the exporter can link this crate without the fmi2 symbols.
//!
//! See README.md for the rules in short.

pub mod analysis;
pub mod config;
pub mod controller;
pub mod fmu;
pub mod from_machine;

pub use config::{
    BearingAxes, BearingConfig, ChannelConfig, ChannelFaults, ConfigError, ControlMode, ControllerConfig, FeedForward,
    ForceLawGains, GainChange, MagnetConstants, PidGains, Probe, SamplingFaults, SensorBias, SensorStuck, JITTER_MAX_FRACTION,
    PROBE_MAX_AMPLITUDE,
};
pub use controller::{ChannelOutputs, Controller, InexactSampling, StateError, StepError};
