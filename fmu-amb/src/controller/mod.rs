//! The controller of a machine: one [`Channel`] per AMB axis (y and z of each radial AMB, x of the
//! axial AMB), in the order of [`ControllerConfig::channels`].
//!
//! # Sign convention (shared with the rotor FMU)
//! For every channel the axis has a "+" magnet on its + side and a "-" magnet on its - side; a
//! magnet pulls the rotor towards itself. Y (sensor signal, m) is positive when the rotor is
//! displaced towards the "+" magnet. The commands are
//! ```text
//! I_cc(+ magnet) = clamp(I0 - I*, 0, Imax),    I_cc(- magnet) = clamp(I0 + I*, 0, Imax)
//! ```
//! with I* = A_pr Y + ...: positive A_pr, B_dif are stabilising (Y > 0 lowers the current of the
//! magnet the rotor approaches). The net force towards + is
//! F = C (I_plus/(S0 - Y))^2 - C (I_minus/(S0 + Y))^2, C = G_m L0 S0 / 2.
//!
//! # Sampling
//! See [`sampler`]: a step from t to t + h processes updates in (t, t + h] and samples in
//! [t, t + h); samples strictly inside a step use the input held over the step and raise a
//! one-time warning ([`Controller::take_warnings`]).
//!
//! # State
//! [`Controller`] is `Clone`; [`Controller::save_state`] / [`Controller::restore_state`] write and
//! read the state as little-endian 64-bit words in a fixed order (header: magic, version, channel
//! count; then per channel [`channel::CHANNEL_STATE_WORDS`] words and the
//! [`sampling_faults::SAMPLING_STATE_WORDS`] of its sampling faults, their streams' positions
//! included). A restored controller continues bit-identically.

pub mod channel;
pub mod force_law;
pub mod pid;
pub mod sampler;
pub mod sampling_faults;

pub use channel::{Channel, ChannelOutputs, ChannelParams, ChannelState, InexactSampling};
pub use force_law::MagnetPair;

use crate::config::{ControllerConfig, ForceLawGains, PidGains, Probe};
use channel::CHANNEL_STATE_WORDS;
use sampling_faults::{SamplingFaultState, SAMPLING_STATE_WORDS};
use crate::config::SamplingFaults;
use fmi_slave::model_description::readable;
use std::fmt;

const STATE_MAGIC: u64 = u64::from_le_bytes(*b"AMBCTRL\0");
const STATE_VERSION: u64 = 2;
const HEADER_WORDS: usize = 3;

/// The controller of all channels.
#[derive(Clone, Debug, PartialEq)]
pub struct Controller {
    names: Vec<String>,
    channels: Vec<Channel>,
    t2: f64,
    /// The ends of the runs of consecutive channels with one sampler (one run when every
    /// bearing samples at the same t0), stepped together ([`channel::step_together`]).
    sampler_runs: Vec<usize>,
}

/// A state buffer that does not fit this controller.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StateError {
    WrongLength { expected: usize, found: usize },
    WrongHeader,
    WrongChannelCount { expected: usize, found: u64 },
    CorruptFlag { channel: usize },
}

impl fmt::Display for StateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StateError::WrongLength { expected, found } => write!(f, "controller state has {found} bytes, expected {expected}"),
            StateError::WrongHeader => write!(f, "controller state: wrong magic or version"),
            StateError::WrongChannelCount { expected, found } => write!(f, "controller state for {found} channels, this controller has {expected}"),
            StateError::CorruptFlag { channel } => write!(f, "controller state: corrupt flag in channel {channel}"),
        }
    }
}

impl std::error::Error for StateError {}

/// A step request the controller refuses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepError {
    pub t: f64,
    pub h: f64,
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "do_step(t = {}, h = {}): t and h must be finite and h >= 0", readable(self.t), readable(self.h))
    }
}

impl std::error::Error for StepError {}

/// The ends of the runs of consecutive `channels` that share one sampler.
fn sampler_runs(channels: &[Channel]) -> Vec<usize> {
    let mut ends: Vec<usize> = (1..channels.len()).filter(|&i| channels[i].params.sampler != channels[i - 1].params.sampler).collect();
    ends.push(channels.len());
    ends
}

impl Controller {
    /// Build all channels from a validated configuration, at the start time `t_start`.
    pub fn new(cfg: &ControllerConfig, t_start: f64) -> Self {
        let mut names = Vec::new();
        let mut channels = Vec::new();
        for (index, (name, t0, ch)) in cfg.channels().into_iter().enumerate() {
            names.push(name);
            channels.push(Channel::new(ChannelParams::new(ch, t0, cfg.t2(), cfg.mode(), index), t_start));
        }
        let sampler_runs = sampler_runs(&channels);
        Controller { names, channels, t2: cfg.t2(), sampler_runs }
    }

    /// Back to the initial state at `t_start` (inputs kept).
    pub fn reset(&mut self, t_start: f64) {
        for ch in &mut self.channels {
            ch.reset(t_start);
        }
    }

    pub fn t2(&self) -> f64 {
        self.t2
    }

    pub fn len(&self) -> usize {
        self.channels.len()
    }

    pub fn is_empty(&self) -> bool {
        self.channels.is_empty()
    }

    /// Channel names `<bearing>.<axis>` in channel order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    pub fn channel(&self, i: usize) -> &Channel {
        &self.channels[i]
    }

    pub fn channel_mut(&mut self, i: usize) -> &mut Channel {
        &mut self.channels[i]
    }

    /// Set the sensor signal Y_s (m) of channel `i`.
    pub fn set_sensor(&mut self, i: usize, y_s: f64) {
        self.channels[i].state.y_s = y_s;
    }

    /// Set the excitation current (A) of channel `i`.
    pub fn set_excitation(&mut self, i: usize, current: f64) {
        self.channels[i].state.excitation = current;
    }

    /// Replace the sine generator of channel `i` (validated by the caller); from the next sample.
    pub fn set_probe(&mut self, i: usize, probe: Probe) {
        self.channels[i].state.probe = probe;
    }

    /// Replace the PID gains of channel `i`; used from the next update instant.
    pub fn set_pid_gains(&mut self, i: usize, g: PidGains) {
        self.channels[i].state.pid = g;
    }

    /// Replace the force-law gains of channel `i`; used from the next update instant.
    pub fn set_force_law_gains(&mut self, i: usize, g: ForceLawGains) {
        self.channels[i].state.law = g;
    }

    /// Replace the sampling faults of channel `i` (validated by the caller); from the next sample.
    pub fn set_sampling_faults(&mut self, i: usize, f: SamplingFaults) {
        self.channels[i].sampling.set(f);
    }

    /// The samples channel `i` has lost so far.
    pub fn samples_lost(&self, i: usize) -> u64 {
        self.channels[i].sampling.lost_count
    }

    pub fn outputs(&self, i: usize) -> ChannelOutputs {
        self.channels[i].state.out
    }

    /// Advance all channels from `t` to `t + h`. No allocation.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepError> {
        if !(t.is_finite() && h.is_finite() && h >= 0.0) {
            return Err(StepError { t, h });
        }
        let mut start = 0;
        for &end in &self.sampler_runs {
            channel::step_together(&mut self.channels[start..end], t, h);
            start = end;
        }
        Ok(())
    }

    /// Whether a restored controller can continue at the communication point `t`
    /// ([`channel::ChannelState::check`] of every channel); the error names the channel.
    pub fn check_restored(&self, t: f64) -> Result<(), String> {
        for (name, ch) in self.names.iter().zip(&self.channels) {
            ch.state.check(&ch.params, t).map_err(|e| format!("controller channel {name}: {e}"))?;
            if !ch.sampling.is_finite() {
                return Err(format!("controller channel {name}: a number of the sampling faults' state is not finite"));
            }
        }
        Ok(())
    }

    /// True when some channel has a warning not yet taken.
    pub fn has_warning(&self) -> bool {
        self.channels.iter().any(|c| c.state.warning_pending)
    }

    /// The pending one-time warnings as (channel index, details); each is returned once.
    pub fn take_warnings(&mut self) -> Vec<(usize, InexactSampling)> {
        let mut v = Vec::new();
        for (i, ch) in self.channels.iter_mut().enumerate() {
            if let Some(w) = ch.take_warning() {
                v.push((i, w));
            }
        }
        v
    }

    /// Text of a warning for the log.
    pub fn warning_message(&self, channel: usize, w: &InexactSampling) -> String {
        format!(
            "channel {}: sample instant t_k = {} lies strictly inside the communication step [{}, {}]; \
             the input held over the step (its value at {}) is used. Use a communication step that \
             divides T2 = {} and the bearing's t0 for exact sampling (reported once per channel).",
            self.names[channel],
            readable(w.t_k),
            readable(w.t),
            readable(w.t + w.h),
            readable(w.t),
            readable(self.t2)
        )
    }

    /// Size in bytes of a saved state.
    pub fn state_size(&self) -> usize {
        8 * (HEADER_WORDS + (CHANNEL_STATE_WORDS + SAMPLING_STATE_WORDS) * self.channels.len())
    }

    /// Append the state to `out` (little-endian 64-bit words).
    pub fn save_state_into(&self, out: &mut Vec<u8>) {
        out.reserve(self.state_size());
        for w in [STATE_MAGIC, STATE_VERSION, self.channels.len() as u64] {
            out.extend_from_slice(&w.to_le_bytes());
        }
        let mut words = [0u64; CHANNEL_STATE_WORDS];
        let mut sampling = [0u64; SAMPLING_STATE_WORDS];
        for ch in &self.channels {
            ch.state.write_words(&mut words);
            ch.sampling.write_words(&mut sampling);
            for w in words.iter().chain(&sampling) {
                out.extend_from_slice(&w.to_le_bytes());
            }
        }
    }

    /// The state as bytes.
    pub fn save_state(&self) -> Vec<u8> {
        let mut v = Vec::with_capacity(self.state_size());
        self.save_state_into(&mut v);
        v
    }

    /// Restore a state saved by a controller built from the same configuration. On error nothing
    /// changes.
    pub fn restore_state(&mut self, bytes: &[u8]) -> Result<(), StateError> {
        if bytes.len() != self.state_size() {
            return Err(StateError::WrongLength { expected: self.state_size(), found: bytes.len() });
        }
        let word = |i: usize| u64::from_le_bytes(bytes[8 * i..8 * i + 8].try_into().expect("8 bytes"));
        if word(0) != STATE_MAGIC || word(1) != STATE_VERSION {
            return Err(StateError::WrongHeader);
        }
        if word(2) != self.channels.len() as u64 {
            return Err(StateError::WrongChannelCount { expected: self.channels.len(), found: word(2) });
        }
        let mut states = Vec::with_capacity(self.channels.len());
        let per_channel = CHANNEL_STATE_WORDS + SAMPLING_STATE_WORDS;
        for c in 0..self.channels.len() {
            let first = HEADER_WORDS + c * per_channel;
            let mut w = [0u64; CHANNEL_STATE_WORDS];
            for (j, x) in w.iter_mut().enumerate() {
                *x = word(first + j);
            }
            let mut f = [0u64; SAMPLING_STATE_WORDS];
            for (j, x) in f.iter_mut().enumerate() {
                *x = word(first + CHANNEL_STATE_WORDS + j);
            }
            let corrupt = StateError::CorruptFlag { channel: c };
            let state = ChannelState::from_words(&w).ok_or(corrupt.clone())?;
            states.push((state, SamplingFaultState::from_words(&f, c).ok_or(corrupt)?));
        }
        for (ch, (s, f)) in self.channels.iter_mut().zip(states) {
            ch.state = s;
            ch.sampling = f;
        }
        Ok(())
    }
}
