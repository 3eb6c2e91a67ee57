//! One channel: the sampling clock, the control law (PID or force law), the clamps and the faults
//! of one AMB axis (an opposed magnet pair).
//!
//! Inputs (held between communication points): the sensor signal Y_s (m, positive towards the "+"
//! magnet) and an excitation current (A) added to I* (ISO 14839-3 sensitivity measurements).
//! Both are read at the sampling instants (S_k) and, like the displacement, act on the output from
//! the next update (one-sample computation delay for everything the controller reads). The
//! channel's sine generator ([`Probe`], tunable) adds its current at t_k to the excitation read
//! at S_k, a lost sample included (the generator is the controller's, not the sensor's).
//!
//! Outputs (change only at update instants U_k, held in between):
//! - `i_cc_plus`  = clamp(I0 - I*, 0, Imax): current command of the "+" magnet (the one on the +
//!   side, pulling the rotor towards +);
//! - `i_cc_minus` = clamp(I0 + I*, 0, Imax): current command of the "-" magnet;
//! - `i_star` = I* (A), before the clamps;
//! - `y_used`: the control error, the sampled displacement Y_{k-1} used by the law for the
//!   current output (error = Y - 0, positive towards the "+" magnet).
//!
//! Start-up: before any sample the law sees no signal and I* is the feed-forward alone. At the first
//! sample the "previous" sample Y_{k-2} is taken equal to it (no derivative kick).
//!
//! Faults (times with the sampler's tolerance, see [`super::sampler`]):
//! - no force from t_fail: at every update instant t_k >= t_fail both commands are 0 (the law still
//!   runs: `i_star` shows what it asks for; the anti-windup still sees the unclamped commands);
//! - gain change at t_change: the update at the first t_k >= t_change uses the new gains (they stay
//!   until changed by the user);
//! - sensor stuck at t_stuck: the samples at t_k >= t_stuck read the stuck value (the given one, or
//!   the value read at the first such instant); visible on the outputs one update later, by the
//!   computation delay;
//! - sensor bias at t_bias: the samples at t_k >= t_bias read Y_s + offset;
//! - lost samples and sampling jitter ([`super::sampling_faults`]): a lost sample reads the
//!   previous sample again; a jittered sample reads the input at its deviated instant. Both act
//!   before the bias and the stuck sensor, which act on what was sampled.
//!
//! Nothing here allocates; the state is `Copy`, the sampling faults' streams beside it.

use super::force_law::MagnetPair;
use super::pid::pid_update;
use super::sampler::{Event, Sampler, SamplerState};
use super::sampling_faults::SamplingFaultState;
use crate::config::{ChannelConfig, ControlMode, FeedForward, ForceLawGains, PidGains, Probe, SamplingFaults};

/// Fixed data of a channel, computed once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelParams {
    pub sampler: Sampler,
    pub pair: MagnetPair,
    pub mode: ControlMode,
    /// Constant current added to I* (A): the feed-forward current, or in PID mode the weight turned
    /// into a current with (22) at y = 0.
    pub i_ff: f64,
    /// Constant force added to the desired force in force-law mode (N).
    pub f_ff: f64,
    pub initial_pid: PidGains,
    pub initial_law: ForceLawGains,
    pub initial_probe: Probe,
    pub t_fail: Option<f64>,
    pub gain_change: Option<(f64, PidGains, ForceLawGains)>,
    pub stuck: Option<(f64, Option<f64>)>,
    pub bias: Option<(f64, f64)>,
    /// The sampling faults at the start (tunable during a run).
    pub sampling: SamplingFaults,
    /// The channel's index in the controller (it numbers the sampling faults' streams).
    pub index: usize,
}

impl ChannelParams {
    pub fn new(cfg: &ChannelConfig, t0: f64, t2: f64, mode: ControlMode, index: usize) -> Self {
        let pair = MagnetPair::new(cfg.magnet.g_m, cfg.magnet.l0, cfg.magnet.s0, cfg.i0, cfg.imax);
        let (i_ff, f_ff) = match (cfg.feed_forward, mode) {
            (FeedForward::None, _) => (0.0, 0.0),
            (FeedForward::Current(i), _) => (i, 0.0),
            (FeedForward::Weight { m0, g }, ControlMode::ForceLaw) => (0.0, m0 * g),
            (FeedForward::Weight { m0, g }, ControlMode::Pid) => (pair.control_current(m0 * g, 0.0), 0.0),
        };
        let f = &cfg.faults;
        ChannelParams {
            sampler: Sampler::new(t0, t2),
            pair,
            mode,
            i_ff,
            f_ff,
            initial_pid: cfg.pid,
            initial_law: cfg.force_law,
            initial_probe: cfg.probe,
            t_fail: f.no_force_from,
            gain_change: f.gain_change.map(|g| (g.t_change, g.pid, g.force_law)),
            stuck: f.sensor_stuck.map(|s| (s.t_stuck, s.value)),
            bias: f.sensor_bias.map(|b| (b.t_bias, b.offset)),
            sampling: f.sampling,
            index,
        }
    }
}

/// The outputs of a channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelOutputs {
    /// Control error: the sampled displacement Y_{k-1} used by the current output (m).
    pub y_used: f64,
    /// I* (A).
    pub i_star: f64,
    /// Current command of the "+" magnet (A).
    pub i_cc_plus: f64,
    /// Current command of the "-" magnet (A).
    pub i_cc_minus: f64,
}

/// The first sample taken strictly inside a communication step (input zero-order held).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InexactSampling {
    /// The sample instant t_k.
    pub t_k: f64,
    /// The communication step that contained it.
    pub t: f64,
    pub h: f64,
}

/// The state of a channel (everything that changes during a run, inputs and tunables included).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelState {
    /// Input: sensor signal Y_s (m).
    pub y_s: f64,
    /// Input: excitation current (A).
    pub excitation: f64,
    pub clock: SamplerState,
    /// Samples taken so far.
    pub samples_taken: u64,
    /// Latest sample (Y_{k-1} at the next update).
    pub y_last: f64,
    /// The one before (Y_{k-2} at the next update).
    pub y_before_last: f64,
    /// Excitation read with the latest sample.
    pub excitation_last: f64,
    /// Integral sum Y_{k-1} + Y_{k-2} + ... (as accepted by the anti-windup).
    pub sum: f64,
    /// Active gains (tunable).
    pub pid: PidGains,
    pub law: ForceLawGains,
    /// The sine generator (tunable).
    pub probe: Probe,
    pub gain_change_done: bool,
    pub stuck_captured: bool,
    pub stuck_value: f64,
    pub out: ChannelOutputs,
    /// First inexact sampling (kept for the log).
    pub inexact: Option<InexactSampling>,
    /// Not yet taken by [`Channel::take_warning`].
    pub warning_pending: bool,
}

/// Number of 8-byte words of a serialised [`ChannelState`].
pub const CHANNEL_STATE_WORDS: usize = 28;

fn b(x: bool) -> u64 {
    x as u64
}

impl ChannelState {
    /// Little-endian words in a fixed order (f64 as bits).
    pub fn write_words(&self, w: &mut [u64; CHANNEL_STATE_WORDS]) {
        let ie = self.inexact.unwrap_or(InexactSampling { t_k: 0.0, t: 0.0, h: 0.0 });
        *w = [
            self.y_s.to_bits(),
            self.excitation.to_bits(),
            self.clock.next_update,
            self.clock.next_sample,
            self.samples_taken,
            self.y_last.to_bits(),
            self.y_before_last.to_bits(),
            self.excitation_last.to_bits(),
            self.sum.to_bits(),
            self.pid.a_pr.to_bits(),
            self.pid.b_dif.to_bits(),
            self.pid.c_int.to_bits(),
            self.law.k_d.to_bits(),
            self.law.d_d.to_bits(),
            b(self.gain_change_done),
            b(self.stuck_captured),
            self.stuck_value.to_bits(),
            self.out.y_used.to_bits(),
            self.out.i_star.to_bits(),
            self.out.i_cc_plus.to_bits(),
            self.out.i_cc_minus.to_bits(),
            b(self.inexact.is_some()),
            ie.t_k.to_bits(),
            ie.t.to_bits(),
            ie.h.to_bits(),
            b(self.warning_pending),
            self.probe.amplitude.to_bits(),
            self.probe.frequency.to_bits(),
        ];
    }

    /// Inverse of [`ChannelState::write_words`]; `None` if a flag word is not 0/1.
    pub fn from_words(w: &[u64; CHANNEL_STATE_WORDS]) -> Option<Self> {
        let flag = |x: u64| match x {
            0 => Some(false),
            1 => Some(true),
            _ => None,
        };
        let f = f64::from_bits;
        Some(ChannelState {
            y_s: f(w[0]),
            excitation: f(w[1]),
            clock: SamplerState { next_update: w[2], next_sample: w[3] },
            samples_taken: w[4],
            y_last: f(w[5]),
            y_before_last: f(w[6]),
            excitation_last: f(w[7]),
            sum: f(w[8]),
            pid: PidGains { a_pr: f(w[9]), b_dif: f(w[10]), c_int: f(w[11]) },
            law: ForceLawGains { k_d: f(w[12]), d_d: f(w[13]) },
            probe: Probe { amplitude: f(w[26]), frequency: f(w[27]) },
            gain_change_done: flag(w[14])?,
            stuck_captured: flag(w[15])?,
            stuck_value: f(w[16]),
            out: ChannelOutputs { y_used: f(w[17]), i_star: f(w[18]), i_cc_plus: f(w[19]), i_cc_minus: f(w[20]) },
            inexact: if flag(w[21])? { Some(InexactSampling { t_k: f(w[22]), t: f(w[23]), h: f(w[24]) }) } else { None },
            warning_pending: flag(w[25])?,
        })
    }
}

impl ChannelState {
    /// The state at `t_start` before any sample, with the inputs `y_s` and `excitation`.
    fn initial(p: &ChannelParams, t_start: f64, y_s: f64, excitation: f64) -> ChannelState {
        ChannelState {
            y_s,
            excitation,
            clock: p.sampler.start(t_start),
            samples_taken: 0,
            y_last: 0.0,
            y_before_last: 0.0,
            excitation_last: 0.0,
            sum: 0.0,
            pid: p.initial_pid,
            law: p.initial_law,
            probe: p.initial_probe,
            gain_change_done: false,
            stuck_captured: false,
            stuck_value: 0.0,
            out: ChannelOutputs { y_used: 0.0, i_star: 0.0, i_cc_plus: 0.0, i_cc_minus: 0.0 },
            inexact: None,
            warning_pending: false,
        }
    }

    /// Whether a restored state can continue at the communication point `t`: every number
    /// finite, and the clock where a run reaching `t` leaves it (the instants of the next update
    /// and sample those [`Sampler::start`] gives for `t`, within one instant), so that the next
    /// step processes only its own instants.
    pub fn check(&self, p: &ChannelParams, t: f64) -> Result<(), String> {
        let inexact = self.inexact.map_or([0.0; 3], |w| [w.t_k, w.t, w.h]);
        let numbers = [
            self.y_s,
            self.excitation,
            self.y_last,
            self.y_before_last,
            self.excitation_last,
            self.sum,
            self.pid.a_pr,
            self.pid.b_dif,
            self.pid.c_int,
            self.law.k_d,
            self.law.d_d,
            self.probe.amplitude,
            self.probe.frequency,
            self.stuck_value,
            self.out.y_used,
            self.out.i_star,
            self.out.i_cc_plus,
            self.out.i_cc_minus,
        ];
        if numbers.iter().chain(&inexact).any(|x| !x.is_finite()) {
            return Err("a number of the channel's state is not finite".to_owned());
        }
        if let Err(e) = self.probe.validate("probe", p.sampler.t2) {
            return Err(format!("its sine generator: {e}"));
        }
        let expected = p.sampler.start(t);
        let SamplerState { next_update, next_sample } = self.clock;
        let near = next_sample.abs_diff(expected.next_sample) <= 1;
        let ordered = next_update == next_sample || next_update == next_sample.wrapping_add(1);
        if !(near && ordered) {
            return Err(format!(
                "its clock (next update {next_update}, next sample {next_sample}) does not belong to the time {} (next sample {})",
                fmi_slave::model_description::readable(t),
                expected.next_sample
            ));
        }
        Ok(())
    }
}

/// One channel.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    pub params: ChannelParams,
    pub state: ChannelState,
    pub sampling: SamplingFaultState,
}

impl Channel {
    /// A channel at the start time `t_start` (initial outputs as an update at t_start with no
    /// samples: I* = feed-forward; faults whose time is <= t_start already act).
    pub fn new(params: ChannelParams, t_start: f64) -> Self {
        let state = ChannelState::initial(&params, t_start, 0.0, 0.0);
        let sampling = SamplingFaultState::new(params.sampling, params.index);
        let mut ch = Channel { params, state, sampling };
        ch.update(t_start);
        ch
    }

    /// Back to the initial state at `t_start` (inputs kept).
    pub fn reset(&mut self, t_start: f64) {
        self.state = ChannelState::initial(&self.params, t_start, self.state.y_s, self.state.excitation);
        self.sampling = SamplingFaultState::new(self.sampling.settings, self.params.index);
        self.update(t_start);
    }

    pub fn outputs(&self) -> ChannelOutputs {
        self.state.out
    }

    /// Set the inputs (held until changed).
    pub fn set_inputs(&mut self, y_s: f64, excitation: f64) {
        self.state.y_s = y_s;
        self.state.excitation = excitation;
    }

    /// Process the step from `t` to `t + h` (see [`super::sampler`] for which instants).
    pub fn do_step(&mut self, t: f64, h: f64) {
        let t_end = t + h;
        let sampler = self.params.sampler;
        let mut clock = self.state.clock;
        self.sampling.begin_step(self.state.y_s, t);
        while let Some(ev) = sampler.next_event(&mut clock, t, t_end) {
            self.process(ev, t, h);
        }
        self.state.clock = clock;
    }

    /// One event of the step from `t` to `t + h`.
    #[inline]
    fn process(&mut self, ev: Event, t: f64, h: f64) {
        match ev {
            Event::Update { t_k, .. } => self.update(t_k),
            Event::Sample { t_k, exact, .. } => {
                if !exact && self.state.inexact.is_none() {
                    self.state.inexact = Some(InexactSampling { t_k, t, h });
                    self.state.warning_pending = true;
                }
                self.sample(t_k);
            }
        }
    }

    /// The warning about inexact sampling, once (then `None`).
    pub fn take_warning(&mut self) -> Option<InexactSampling> {
        if self.state.warning_pending {
            self.state.warning_pending = false;
            self.state.inexact
        } else {
            None
        }
    }

    /// S_k: read the (held) inputs.
    fn sample(&mut self, t_k: f64) {
        let p = &self.params;
        let s = &mut self.state;
        let faults = &mut self.sampling;
        let excitation = s.excitation + s.probe.current(t_k);
        if faults.is_lost(&p.sampler, t_k) {
            s.y_before_last = s.y_last;
            s.excitation_last = excitation;
            s.samples_taken += 1;
            return;
        }
        let delta = faults.deviation(&p.sampler, t_k);
        let mut y = faults.signal_at(s.y_s, delta);
        if let Some((t_bias, offset)) = p.bias {
            if p.sampler.at_or_after(t_k, t_bias) {
                y += offset;
            }
        }
        if let Some((t_stuck, value)) = p.stuck {
            if p.sampler.at_or_after(t_k, t_stuck) {
                y = match value {
                    Some(v) => v,
                    None => {
                        if !s.stuck_captured {
                            s.stuck_captured = true;
                            s.stuck_value = y;
                        }
                        s.stuck_value
                    }
                };
            }
        }
        s.y_before_last = if s.samples_taken == 0 { y } else { s.y_last };
        s.y_last = y;
        s.excitation_last = excitation;
        s.samples_taken += 1;
    }

    /// U_k: the output for t_k < t < t_{k+1}.
    fn update(&mut self, t_k: f64) {
        let p = &self.params;
        let s = &mut self.state;
        if let Some((t_change, pid, law)) = p.gain_change {
            if !s.gain_change_done && p.sampler.at_or_after(t_k, t_change) {
                s.gain_change_done = true;
                s.pid = pid;
                s.law = law;
            }
        }
        let pair = &p.pair;
        let t2 = p.sampler.t2;
        let (y1, i_star) = if s.samples_taken == 0 {
            (0.0, p.i_ff)
        } else {
            let y1 = s.y_last;
            let y2 = s.y_before_last;
            let offset = p.i_ff + s.excitation_last;
            match p.mode {
                ControlMode::Pid => {
                    let o = pid_update(&s.pid, y1, y2, s.sum, t2, offset, pair.i0, pair.imax);
                    s.sum = o.sum;
                    (y1, o.i_star)
                }
                ControlMode::ForceLaw => {
                    let v = (y1 - y2) / t2;
                    let f = p.f_ff - s.law.k_d * y1 - s.law.d_d * v;
                    (y1, pair.control_current(f, pair.limit_y(y1)) + offset)
                }
            }
        };
        let (mut ip, mut im) = pair.magnet_currents(i_star);
        if let Some(t_fail) = p.t_fail {
            if p.sampler.at_or_after(t_k, t_fail) {
                ip = 0.0;
                im = 0.0;
            }
        }
        s.out = ChannelOutputs { y_used: y1, i_star, i_cc_plus: ip, i_cc_minus: im };
    }
}

/// [`Channel::do_step`] of each of `channels`, which must share one sampler: while their clocks
/// agree (as they do from a common start), the events of the step are found once for all of them.
/// Channels do not depend on each other, so the order in which their events are processed does
/// not change any result.
pub(crate) fn step_together(channels: &mut [Channel], t: f64, h: f64) {
    let Some(first) = channels.first() else { return };
    let sampler = first.params.sampler;
    debug_assert!(channels.iter().all(|ch| ch.params.sampler == sampler));
    let mut clock = first.state.clock;
    if channels.iter().any(|ch| ch.state.clock != clock) {
        channels.iter_mut().for_each(|ch| ch.do_step(t, h));
        return;
    }
    let t_end = t + h;
    channels.iter_mut().for_each(|ch| ch.sampling.begin_step(ch.state.y_s, t));
    while let Some(ev) = sampler.next_event(&mut clock, t, t_end) {
        channels.iter_mut().for_each(|ch| ch.process(ev, t, h));
    }
    channels.iter_mut().for_each(|ch| ch.state.clock = clock);
}
