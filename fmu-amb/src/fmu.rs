//! The controller as an FMI 2.0 Co-Simulation model on `fmi-slave`: the variable table (the same
//! one function builds the modelDescription and the get/set dispatch), get/set, do_step, states.
//!
//! Variables (`<b>` a bearing name, `<b>.<ax>` a channel, ax = y, z or x):
//!
//! | name | causality / variability | unit |
//! |---|---|---|
//! | `T2` | parameter, fixed | s |
//! | `mode` (Integer: 0 pid, 1 force_law) | parameter, fixed | |
//! | `<b>.t0` | parameter, fixed | s |
//! | `<b>.<ax>.Ys`, `<b>.<ax>.I_exc` | input, continuous | m, A |
//! | `<b>.<ax>.Icc_plus`, `Icc_minus`, `I_star`, `error` | output, discrete (no direct feedthrough) | A, A, A, m |
//! | `<b>.<ax>.A_pr`, `B_dif`, `C_int`, `k_d`, `d_d` | parameter, tunable | A/m, A.s/m, A/(m.s), N/m, N.s/m |
//! | `<b>.<ax>.I0`, `Imax` | parameter, fixed | A |
//! | `<b>.<ax>.fault.*` (flags Boolean, times s, values) | parameter, fixed | |
//! | `<b>.<ax>.fault.lost_samples`, `t_lost`, `jitter`, `t_jitter`; Integers `fault.lost_seed`, `fault.jitter_seed` | parameter, tunable | -, s, s, s |
//! | `<b>.<ax>.probe.amplitude`, `probe.frequency`: the sine generator ([`Probe`]) | parameter, tunable | A, Hz |
//! | `<b>.<ax>.samples_lost` (Integer) | output, discrete | |
//!
//! Fault parameters: `fault.no_force` + `fault.t_fail`; `fault.gain_change` + `fault.t_change` +
//! `fault.A_pr`, `fault.B_dif`, `fault.C_int`, `fault.k_d`, `fault.d_d`; `fault.sensor_stuck` +
//! `fault.t_stuck` + `fault.stuck_at_value` + `fault.stuck_value`; `fault.sensor_bias` +
//! `fault.t_bias` + `fault.bias`; the sampling faults (tunable, taken by a running controller at
//! once; [`crate::controller::sampling_faults`]): `fault.lost_samples` (probability per sample) +
//! `fault.t_lost` + `fault.lost_seed`, `fault.jitter` (RMS, at most T2 / 10) + `fault.t_jitter` +
//! `fault.jitter_seed`.
//!
//! Parameters are kept as a draft until fmi2ExitInitializationMode, which validates them
//! ([`ControllerConfig::new`]; an error names the setting) and builds the [`Controller`]. Tunable
//! gains set after that act from the next update instant. The first sample instant that falls
//! strictly inside a communication step makes that step return fmi2Warning with the explanation
//! (once per channel).
//!
//! The magnet constants, the feed-forward and the channel layout come from the configuration
//! (the machine file); they are not FMU variables, so the controller and the rotor FMU cannot be
//! given different magnets.

use std::path::Path;

use fmi_slave::bytes::{ByteReader, ByteWriter};
use fmi_slave::model_description::{
    Causality, Clock, DefaultExperiment, DescriptionError, ModelDescription, ScalarVariable, UnitDefinition, Variability,
};
use fmi_slave::model_description::readable;
use fmi_slave::{CoSimModel, LogSink, Refused, StepOutcome};

use crate::config::*;
use crate::controller::sampler::latest_time;
use crate::controller::Controller;

/// The model identifier (it names the shared library: `fmu_amb.so` / `.dll` / `.dylib`).
pub const MODEL_IDENTIFIER: &str = "fmu_amb";

/// The GUID of the controller FMU of a machine file: ties modelDescription.xml, the machine file
/// and this build together.
pub fn guid(machine_toml: &[u8]) -> String {
    fmi_slave::guid(MODEL_IDENTIFIER, machine_toml, env!("CARGO_PKG_VERSION"))
}

/// Fault settings of a channel as the master sees them: flags and values kept apart, so that a
/// time can be set before its flag.
#[derive(Clone, Debug, PartialEq)]
pub struct FaultDraft {
    pub no_force: bool,
    pub t_fail: f64,
    pub gain_change: bool,
    pub t_change: f64,
    pub pid: PidGains,
    pub law: ForceLawGains,
    pub sensor_stuck: bool,
    pub t_stuck: f64,
    pub stuck_at_value: bool,
    pub stuck_value: f64,
    pub sensor_bias: bool,
    pub t_bias: f64,
    pub bias: f64,
    /// Lost samples and jitter (tunable: a running controller takes them at once).
    pub sampling: SamplingFaults,
}

impl FaultDraft {
    fn new(ch: &ChannelConfig) -> Self {
        let f = &ch.faults;
        let gc = f.gain_change;
        let st = f.sensor_stuck;
        let bi = f.sensor_bias;
        FaultDraft {
            no_force: f.no_force_from.is_some(),
            t_fail: f.no_force_from.unwrap_or(0.0),
            gain_change: gc.is_some(),
            t_change: gc.map_or(0.0, |g| g.t_change),
            pid: gc.map_or(ch.pid, |g| g.pid),
            law: gc.map_or(ch.force_law, |g| g.force_law),
            sensor_stuck: st.is_some(),
            t_stuck: st.map_or(0.0, |s| s.t_stuck),
            stuck_at_value: st.is_some_and(|s| s.value.is_some()),
            stuck_value: st.and_then(|s| s.value).unwrap_or(0.0),
            sensor_bias: bi.is_some(),
            t_bias: bi.map_or(0.0, |b| b.t_bias),
            bias: bi.map_or(0.0, |b| b.offset),
            sampling: f.sampling,
        }
    }

    fn faults(&self) -> ChannelFaults {
        ChannelFaults {
            no_force_from: self.no_force.then_some(self.t_fail),
            gain_change: self
                .gain_change
                .then_some(GainChange { t_change: self.t_change, pid: self.pid, force_law: self.law }),
            sensor_stuck: self
                .sensor_stuck
                .then_some(SensorStuck { t_stuck: self.t_stuck, value: self.stuck_at_value.then_some(self.stuck_value) }),
            sensor_bias: self.sensor_bias.then_some(SensorBias { t_bias: self.t_bias, offset: self.bias }),
            sampling: self.sampling,
        }
    }
}

/// Parameter and input values before (and as of) initialization.
#[derive(Clone, Debug, PartialEq)]
pub struct Draft {
    pub t2: f64,
    pub mode: ControlMode,
    pub bearings: Vec<BearingConfig>,
    /// Per channel, in channel order.
    pub faults: Vec<FaultDraft>,
    /// Per channel: [Ys, I_exc].
    pub inputs: Vec<[f64; 2]>,
}

fn channels_mut(bearings: &mut [BearingConfig]) -> Vec<&mut ChannelConfig> {
    let mut v = Vec::new();
    for b in bearings {
        match &mut b.axes {
            BearingAxes::Radial { y, z } => {
                v.push(y);
                v.push(z);
            }
            BearingAxes::Axial { x } => v.push(x),
        }
    }
    v
}

fn channels(bearings: &[BearingConfig]) -> Vec<&ChannelConfig> {
    let mut v = Vec::new();
    for b in bearings {
        match &b.axes {
            BearingAxes::Radial { y, z } => {
                v.push(y);
                v.push(z);
            }
            BearingAxes::Axial { x } => v.push(x),
        }
    }
    v
}

impl Draft {
    pub fn new(cfg: &ControllerConfig) -> Self {
        let bearings = cfg.bearings().to_vec();
        let faults = channels(&bearings).into_iter().map(FaultDraft::new).collect();
        let n = channels(&bearings).len();
        Draft { t2: cfg.t2(), mode: cfg.mode(), bearings, faults, inputs: vec![[0.0; 2]; n] }
    }

    /// The validated configuration of these values.
    pub fn config(&self) -> Result<ControllerConfig, ConfigError> {
        let mut bearings = self.bearings.clone();
        for (ch, f) in channels_mut(&mut bearings).into_iter().zip(&self.faults) {
            ch.faults = f.faults();
        }
        ControllerConfig::new(self.t2, self.mode, bearings)
    }

    fn channel(&self, i: usize) -> &ChannelConfig {
        channels(&self.bearings)[i]
    }

    /// The channel names `<bearing>.<axis>` in channel order (they prefix the variable names).
    fn channel_names(&self) -> Vec<String> {
        let mut v = Vec::new();
        for b in &self.bearings {
            match b.axes {
                BearingAxes::Radial { .. } => {
                    v.push(format!("{}.y", b.name));
                    v.push(format!("{}.z", b.name));
                }
                BearingAxes::Axial { .. } => v.push(format!("{}.x", b.name)),
            }
        }
        v
    }

    /// Whether `other` describes the same machine: the same bearings and channels with the same
    /// magnets and feed-forward (what the machine file fixes and no variable sets).
    fn check_same_machine(&self, other: &Draft) -> Result<(), String> {
        let kinds = |d: &Draft| d.bearings.iter().map(|b| (b.name.clone(), matches!(b.axes, BearingAxes::Axial { .. }))).collect::<Vec<_>>();
        if kinds(self) != kinds(other) {
            return Err("its bearings are not this machine's".to_owned());
        }
        let fixed = |d: &Draft| channels(&d.bearings).into_iter().map(|c| (c.magnet, c.feed_forward)).collect::<Vec<_>>();
        if fixed(self) != fixed(other) {
            return Err("its magnet constants or feed-forward are not this machine's".to_owned());
        }
        Ok(())
    }

    /// I0 below Imax on every channel, the refusal naming both variables and their values.
    fn check_currents(&self) -> Result<(), String> {
        for (name, c) in self.channel_names().iter().zip(channels(&self.bearings)) {
            if !(c.i0 < c.imax) {
                return Err(format!(
                    "{name}.I0 = {} A must be below {name}.Imax = {} A (set Imax first, or both in one call)",
                    readable(c.i0),
                    readable(c.imax)
                ));
            }
        }
        Ok(())
    }

    /// The jitter of every channel within T2 / 10, the refusal naming the variables.
    fn check_jitter(&self) -> Result<(), String> {
        for (name, f) in self.channel_names().iter().zip(&self.faults) {
            check_jitter(name, f.sampling.jitter_rms, self.t2)?;
        }
        Ok(())
    }

    fn channel_mut(&mut self, i: usize) -> &mut ChannelConfig {
        channels_mut(&mut self.bearings).swap_remove(i)
    }

    fn write(&self, w: &mut ByteWriter) {
        w.put_f64(self.t2);
        w.put_u64(self.mode.code());
        w.put_u64(self.bearings.len() as u64);
        let put_ch = |w: &mut ByteWriter, c: &ChannelConfig| {
            for x in [c.pid.a_pr, c.pid.b_dif, c.pid.c_int, c.force_law.k_d, c.force_law.d_d, c.i0, c.imax] {
                w.put_f64(x);
            }
            for x in [c.magnet.g_m, c.magnet.l0, c.magnet.s0] {
                w.put_f64(x);
            }
            let (tag, a, b) = match c.feed_forward {
                FeedForward::None => (0, 0.0, 0.0),
                FeedForward::Current(i) => (1, i, 0.0),
                FeedForward::Weight { m0, g } => (2, m0, g),
            };
            w.put_u8(tag);
            w.put_f64(a);
            w.put_f64(b);
            w.put_f64(c.probe.amplitude);
            w.put_f64(c.probe.frequency);
        };
        for b in &self.bearings {
            w.put_str(&b.name);
            w.put_f64(b.t0);
            match &b.axes {
                BearingAxes::Radial { y, z } => {
                    w.put_u8(0);
                    put_ch(w, y);
                    put_ch(w, z);
                }
                BearingAxes::Axial { x } => {
                    w.put_u8(1);
                    put_ch(w, x);
                }
            }
        }
        w.put_u64(self.faults.len() as u64);
        for f in &self.faults {
            w.put_bool(f.no_force);
            w.put_f64(f.t_fail);
            w.put_bool(f.gain_change);
            for x in [f.t_change, f.pid.a_pr, f.pid.b_dif, f.pid.c_int, f.law.k_d, f.law.d_d] {
                w.put_f64(x);
            }
            w.put_bool(f.sensor_stuck);
            w.put_f64(f.t_stuck);
            w.put_bool(f.stuck_at_value);
            w.put_f64(f.stuck_value);
            w.put_bool(f.sensor_bias);
            w.put_f64(f.t_bias);
            w.put_f64(f.bias);
            let g = &f.sampling;
            w.put_u32(g.lost_seed);
            w.put_u32(g.jitter_seed);
            for x in [g.lost_probability, g.lost_from, g.jitter_rms, g.jitter_from] {
                w.put_f64(x);
            }
        }
        for i in &self.inputs {
            w.put_f64(i[0]);
            w.put_f64(i[1]);
        }
    }

    fn read(r: &mut ByteReader<'_>) -> Result<Self, String> {
        let t2 = r.f64()?;
        let mode = match r.u64()? {
            0 => ControlMode::Pid,
            1 => ControlMode::ForceLaw,
            m => return Err(format!("controller state: unknown mode {m}")),
        };
        let get_ch = |r: &mut ByteReader<'_>| -> Result<ChannelConfig, String> {
            let mut v = [0.0; 10];
            for x in &mut v {
                *x = r.f64()?;
            }
            let tag = r.u8()?;
            let (a, b) = (r.f64()?, r.f64()?);
            let feed_forward = match tag {
                0 => FeedForward::None,
                1 => FeedForward::Current(a),
                2 => FeedForward::Weight { m0: a, g: b },
                t => return Err(format!("controller state: unknown feed-forward {t}")),
            };
            let probe = Probe { amplitude: r.f64()?, frequency: r.f64()? };
            Ok(ChannelConfig {
                pid: PidGains { a_pr: v[0], b_dif: v[1], c_int: v[2] },
                force_law: ForceLawGains { k_d: v[3], d_d: v[4] },
                i0: v[5],
                imax: v[6],
                magnet: MagnetConstants { g_m: v[7], l0: v[8], s0: v[9] },
                feed_forward,
                faults: ChannelFaults::default(),
                probe,
            })
        };
        let nb = r.u64()? as usize;
        let mut bearings = Vec::new();
        for _ in 0..nb {
            let name = r.string()?;
            let t0 = r.f64()?;
            let axes = match r.u8()? {
                0 => BearingAxes::Radial { y: get_ch(r)?, z: get_ch(r)? },
                1 => BearingAxes::Axial { x: get_ch(r)? },
                k => return Err(format!("controller state: unknown bearing kind {k}")),
            };
            bearings.push(BearingConfig { name, t0, axes });
        }
        let nc = r.u64()? as usize;
        if nc != channels(&bearings).len() {
            return Err("controller state: channel count does not match the bearings".into());
        }
        let mut faults = Vec::new();
        for _ in 0..nc {
            let no_force = r.bool()?;
            let t_fail = r.f64()?;
            let gain_change = r.bool()?;
            let mut v = [0.0; 6];
            for x in &mut v {
                *x = r.f64()?;
            }
            faults.push(FaultDraft {
                no_force,
                t_fail,
                gain_change,
                t_change: v[0],
                pid: PidGains { a_pr: v[1], b_dif: v[2], c_int: v[3] },
                law: ForceLawGains { k_d: v[4], d_d: v[5] },
                sensor_stuck: r.bool()?,
                t_stuck: r.f64()?,
                stuck_at_value: r.bool()?,
                stuck_value: r.f64()?,
                sensor_bias: r.bool()?,
                t_bias: r.f64()?,
                bias: r.f64()?,
                sampling: read_sampling(r)?,
            });
        }
        let mut inputs = Vec::new();
        for _ in 0..nc {
            inputs.push([r.f64()?, r.f64()?]);
        }
        Ok(Draft { t2, mode, bearings, faults, inputs })
    }
}

fn read_sampling(r: &mut ByteReader<'_>) -> Result<SamplingFaults, String> {
    let (lost_seed, jitter_seed) = (r.u32()?, r.u32()?);
    let (lost_probability, lost_from, jitter_rms, jitter_from) = (r.f64()?, r.f64()?, r.f64()?, r.f64()?);
    Ok(SamplingFaults { lost_probability, lost_seed, lost_from, jitter_rms, jitter_seed, jitter_from })
}

/// The jitter RMS of channel `name` within [`JITTER_MAX_FRACTION`] T2, or why not.
fn check_jitter(name: &str, jitter: f64, t2: f64) -> Result<(), String> {
    let max = JITTER_MAX_FRACTION * t2;
    if jitter <= max {
        return Ok(());
    }
    Err(format!(
        "{name}.fault.jitter = {} s exceeds T2 / 10 = {} s (the sampling instants' deviations are bounded to T2 / 2)",
        readable(jitter),
        readable(max)
    ))
}

/// Per-channel Real quantities.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChanReal {
    Ys,
    IExc,
    IccPlus,
    IccMinus,
    IStar,
    Error,
    APr,
    BDif,
    CInt,
    KD,
    DD,
    I0,
    Imax,
    TFail,
    TChange,
    FaultAPr,
    FaultBDif,
    FaultCInt,
    FaultKD,
    FaultDD,
    TStuck,
    StuckValue,
    TBias,
    Bias,
    LostSamples,
    TLost,
    Jitter,
    TJitter,
    ProbeAmplitude,
    ProbeFrequency,
}

impl ChanReal {
    /// The controller's outputs, computed at its update instants and never set.
    fn is_output(self) -> bool {
        matches!(self, ChanReal::IccPlus | ChanReal::IccMinus | ChanReal::IStar | ChanReal::Error)
    }

    /// The inputs, which the running controller samples.
    fn is_input(self) -> bool {
        matches!(self, ChanReal::Ys | ChanReal::IExc)
    }

    /// The sampling faults, tunable (the running controller takes them at once).
    fn is_sampling_fault(self) -> bool {
        matches!(self, ChanReal::LostSamples | ChanReal::TLost | ChanReal::Jitter | ChanReal::TJitter)
    }

    /// The sine generator's settings, tunable (the running controller takes them at once).
    fn is_probe(self) -> bool {
        matches!(self, ChanReal::ProbeAmplitude | ChanReal::ProbeFrequency)
    }

    /// The tunable gains, which the running controller holds.
    fn is_gain(self) -> bool {
        matches!(self, ChanReal::APr | ChanReal::BDif | ChanReal::CInt | ChanReal::KD | ChanReal::DD)
    }
}

/// Per-channel Boolean quantities (fault switches).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChanBool {
    NoForce,
    GainChange,
    SensorStuck,
    StuckAtValue,
    SensorBias,
}

/// What a Real value reference stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RealVar {
    T2,
    T0(usize),
    Chan(usize, ChanReal),
}

use Causality as C;
use Variability as V;

const CHAN_REALS: [(ChanReal, &str, C, V, &str, &str); 30] = [
    (ChanReal::Ys, "Ys", C::Input, V::Continuous, "m", "sensor signal Y_s, positive towards the + magnet"),
    (ChanReal::IExc, "I_exc", C::Input, V::Continuous, "A", "excitation current added to I* (sampled with Y_s)"),
    (ChanReal::IccPlus, "Icc_plus", C::Output, V::Discrete, "A", "current command of the + magnet: clamp(I0 - I*, 0, Imax)"),
    (ChanReal::IccMinus, "Icc_minus", C::Output, V::Discrete, "A", "current command of the - magnet: clamp(I0 + I*, 0, Imax)"),
    (ChanReal::IStar, "I_star", C::Output, V::Discrete, "A", "control current I* before the clamps"),
    (ChanReal::Error, "error", C::Output, V::Discrete, "m", "control error: the sampled Y_(k-1) used by the current output"),
    (ChanReal::APr, "A_pr", C::Parameter, V::Tunable, "A/m", "proportional gain A_pr"),
    (ChanReal::BDif, "B_dif", C::Parameter, V::Tunable, "A.s/m", "differential gain B_dif"),
    (ChanReal::CInt, "C_int", C::Parameter, V::Tunable, "A/(m.s)", "integral gain C_int"),
    (ChanReal::KD, "k_d", C::Parameter, V::Tunable, "N/m", "force-law stiffness k_d: F = -k_d y - d_d y'"),
    (ChanReal::DD, "d_d", C::Parameter, V::Tunable, "N.s/m", "force-law damping d_d"),
    (ChanReal::I0, "I0", C::Parameter, V::Fixed, "A", "bias current I0"),
    (ChanReal::Imax, "Imax", C::Parameter, V::Fixed, "A", "maximum coil current Imax"),
    (ChanReal::TFail, "fault.t_fail", C::Parameter, V::Fixed, "s", "no-force fault: time"),
    (ChanReal::TChange, "fault.t_change", C::Parameter, V::Fixed, "s", "gain-change fault: time"),
    (ChanReal::FaultAPr, "fault.A_pr", C::Parameter, V::Fixed, "A/m", "gain-change fault: new A_pr"),
    (ChanReal::FaultBDif, "fault.B_dif", C::Parameter, V::Fixed, "A.s/m", "gain-change fault: new B_dif"),
    (ChanReal::FaultCInt, "fault.C_int", C::Parameter, V::Fixed, "A/(m.s)", "gain-change fault: new C_int"),
    (ChanReal::FaultKD, "fault.k_d", C::Parameter, V::Fixed, "N/m", "gain-change fault: new k_d"),
    (ChanReal::FaultDD, "fault.d_d", C::Parameter, V::Fixed, "N.s/m", "gain-change fault: new d_d"),
    (ChanReal::TStuck, "fault.t_stuck", C::Parameter, V::Fixed, "s", "sensor-stuck fault: time"),
    (ChanReal::StuckValue, "fault.stuck_value", C::Parameter, V::Fixed, "m", "sensor-stuck fault: value (if stuck_at_value)"),
    (ChanReal::TBias, "fault.t_bias", C::Parameter, V::Fixed, "s", "sensor-bias fault: time"),
    (ChanReal::Bias, "fault.bias", C::Parameter, V::Fixed, "m", "sensor-bias fault: offset"),
    (ChanReal::LostSamples, "fault.lost_samples", C::Parameter, V::Tunable, "", "probability that a sample is lost (the previous sample is read again), from fault.t_lost"),
    (ChanReal::TLost, "fault.t_lost", C::Parameter, V::Tunable, "s", "lost-samples fault: time"),
    (ChanReal::Jitter, "fault.jitter", C::Parameter, V::Tunable, "s", "RMS of the sampling instants' deviation from t0 + k T2 (at most T2 / 10), from fault.t_jitter"),
    (ChanReal::TJitter, "fault.t_jitter", C::Parameter, V::Tunable, "s", "jitter fault: time"),
    (ChanReal::ProbeAmplitude, "probe.amplitude", C::Parameter, V::Tunable, "A", "sine generator: amplitude of the current amplitude sin(2 pi frequency t_k) added to I_exc at each sample (0 = off)"),
    (ChanReal::ProbeFrequency, "probe.frequency", C::Parameter, V::Tunable, "Hz", "sine generator: frequency, below the Nyquist frequency 1 / (2 T2)"),
];

const CHAN_BOOLS: [(ChanBool, &str, &str); 5] = [
    (ChanBool::NoForce, "fault.no_force", "no-force fault on: both magnets 0 A from fault.t_fail"),
    (ChanBool::GainChange, "fault.gain_change", "gain-change fault on: fault.* gains from fault.t_change"),
    (ChanBool::SensorStuck, "fault.sensor_stuck", "sensor-stuck fault on, from fault.t_stuck"),
    (ChanBool::StuckAtValue, "fault.stuck_at_value", "stuck at fault.stuck_value (else at the reading at t_stuck)"),
    (ChanBool::SensorBias, "fault.sensor_bias", "sensor-bias fault on: fault.bias added from fault.t_bias"),
];

/// What an Integer value reference stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IntVar {
    Mode,
    /// The seeds of channel i's lost-sample and jitter streams (tunable).
    LostSeed(usize),
    JitterSeed(usize),
    /// Output: the samples channel i has lost so far.
    SamplesLost(usize),
}

/// Value-reference tables (index = value reference, per type).
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub reals: Vec<RealVar>,
    pub bools: Vec<(usize, ChanBool)>,
    pub ints: Vec<IntVar>,
}

/// The sampling periods the controller accepts (s).
const T2_RANGE: (f64, f64) = machine::SAMPLING_PERIOD_RANGE;

/// The most samples one fmi2DoStep may take, so that every call returns in bounded time (about
/// 0.03 s of computing for the test stand's five channels); a longer communication step is
/// refused with fmi2Error and the instance stays usable.
pub const MAX_SAMPLES_PER_CALL: f64 = 1e6;

/// Value reference of the Integer `mode`.
const VR_MODE: u32 = 0;

fn units() -> Vec<UnitDefinition> {
    [
        ("m", [0, 1, 0, 0, 0, 0, 0, 0]),
        ("s", [0, 0, 1, 0, 0, 0, 0, 0]),
        ("A", [0, 0, 0, 1, 0, 0, 0, 0]),
        ("A/m", [0, -1, 0, 1, 0, 0, 0, 0]),
        ("A.s/m", [0, -1, 1, 1, 0, 0, 0, 0]),
        ("A/(m.s)", [0, -1, -1, 1, 0, 0, 0, 0]),
        ("N/m", [1, 0, -2, 0, 0, 0, 0, 0]),
        ("N.s/m", [1, 0, -1, 0, 0, 0, 0, 0]),
        ("Hz", [0, 0, -1, 0, 0, 0, 0, 0]),
    ]
    .into_iter()
    .map(|(n, e)| UnitDefinition::si(n, e))
    .collect()
}

/// The range a channel's input or parameter may take: physical bounds (currents and times are
/// not negative) and, for gains, sensor values and offsets, limits far beyond any machine's
/// (the test stand's A_pr is 6000 A/m, its gap 0.3 mm) that still refuse nonsense.
fn chan_range(q: ChanReal) -> Option<(f64, f64)> {
    Some(match q {
        ChanReal::Ys | ChanReal::StuckValue | ChanReal::Bias => (-1.0, 1.0),
        ChanReal::IExc => (-1e4, 1e4),
        ChanReal::APr | ChanReal::FaultAPr => (-1e9, 1e9),
        ChanReal::BDif | ChanReal::FaultBDif => (-1e7, 1e7),
        ChanReal::CInt | ChanReal::FaultCInt => (-1e13, 1e13),
        ChanReal::KD | ChanReal::FaultKD => (-1e13, 1e13),
        ChanReal::DD | ChanReal::FaultDD => (-1e10, 1e10),
        ChanReal::I0 | ChanReal::Imax => (0.0, f64::MAX),
        ChanReal::TFail | ChanReal::TChange | ChanReal::TStuck | ChanReal::TBias => (0.0, f64::MAX),
        ChanReal::TLost | ChanReal::TJitter => (0.0, f64::MAX),
        ChanReal::LostSamples => (0.0, 1.0),
        ChanReal::Jitter => (0.0, JITTER_MAX_FRACTION * T2_RANGE.1),
        ChanReal::ProbeAmplitude => (0.0, PROBE_MAX_AMPLITUDE),
        ChanReal::ProbeFrequency => (0.0, 0.5 / T2_RANGE.0),
        ChanReal::IccPlus | ChanReal::IccMinus | ChanReal::IStar | ChanReal::Error => return None,
    })
}

fn get_chan_real(d: &Draft, i: usize, q: ChanReal) -> f64 {
    let c = d.channel(i);
    let f = &d.faults[i];
    match q {
        ChanReal::Ys => d.inputs[i][0],
        ChanReal::IExc => d.inputs[i][1],
        ChanReal::IccPlus | ChanReal::IccMinus | ChanReal::IStar | ChanReal::Error => f64::NAN,
        ChanReal::APr => c.pid.a_pr,
        ChanReal::BDif => c.pid.b_dif,
        ChanReal::CInt => c.pid.c_int,
        ChanReal::KD => c.force_law.k_d,
        ChanReal::DD => c.force_law.d_d,
        ChanReal::I0 => c.i0,
        ChanReal::Imax => c.imax,
        ChanReal::TFail => f.t_fail,
        ChanReal::TChange => f.t_change,
        ChanReal::FaultAPr => f.pid.a_pr,
        ChanReal::FaultBDif => f.pid.b_dif,
        ChanReal::FaultCInt => f.pid.c_int,
        ChanReal::FaultKD => f.law.k_d,
        ChanReal::FaultDD => f.law.d_d,
        ChanReal::TStuck => f.t_stuck,
        ChanReal::StuckValue => f.stuck_value,
        ChanReal::TBias => f.t_bias,
        ChanReal::Bias => f.bias,
        ChanReal::LostSamples => f.sampling.lost_probability,
        ChanReal::TLost => f.sampling.lost_from,
        ChanReal::Jitter => f.sampling.jitter_rms,
        ChanReal::TJitter => f.sampling.jitter_from,
        ChanReal::ProbeAmplitude => c.probe.amplitude,
        ChanReal::ProbeFrequency => c.probe.frequency,
    }
}

/// The variable table of a controller: the model description (for the XML and for the generic
/// layer's checks) and the value-reference dispatch, built together.
pub fn build(draft: &Draft, model_identifier: &str, guid: &str) -> Result<(ModelDescription, Table), DescriptionError> {
    let mut md = ModelDescription::new("AMB controller", model_identifier, guid);
    md.description = "Digital AMB controller: sampled PID (Y_(k-1) form) or force-law control, per AMB axis".into();
    md.generation_tool = format!("fmu-amb {}", env!("CARGO_PKG_VERSION"));
    md.version = env!("CARGO_PKG_VERSION").into();
    md.unit_definitions = units();
    md.default_experiment = Some(DefaultExperiment { step_size: Some(draft.t2), ..Default::default() });
    let mut reals: Vec<RealVar> = Vec::new();
    // Reals first: their value reference is their index in `reals`.
    fn push_real(md: &mut ModelDescription, reals: &mut Vec<RealVar>, v: RealVar, sv: ScalarVariable) {
        debug_assert_eq!(sv.value_reference as usize, reals.len());
        md.variables.push(sv);
        reals.push(v);
    }
    let vr = |n: usize| n as u32;
    push_real(
        &mut md,
        &mut reals,
        RealVar::T2,
        ScalarVariable::real("T2", 0, C::Parameter, V::Fixed)
            .start(draft.t2)
            .unit("s")
            .range(T2_RANGE.0, T2_RANGE.1)
            .describe("sampling period T2 (> 0)"),
    );
    for (b, bearing) in draft.bearings.iter().enumerate() {
        let n = reals.len();
        push_real(
            &mut md,
            &mut reals,
            RealVar::T0(b),
            ScalarVariable::real(&format!("{}.t0", bearing.name), vr(n), C::Parameter, V::Fixed)
                .start(bearing.t0)
                .unit("s")
                .range(0.0, f64::MAX)
                .describe("sampling offset t0 of this bearing: samples at t0 + k T2"),
        );
    }
    let names = draft.channel_names();
    for (i, chname) in names.iter().enumerate() {
        for (q, suffix, caus, var, unit, text) in CHAN_REALS {
            let n = reals.len();
            let mut sv = ScalarVariable::real(&format!("{chname}.{suffix}"), vr(n), caus, var).describe(text);
            if !unit.is_empty() {
                sv = sv.unit(unit);
            }
            if caus == C::Output {
                sv = sv.depends_on(&[]);
            } else {
                sv = sv.start(get_chan_real(draft, i, q));
            }
            if let Some((min, max)) = chan_range(q) {
                sv = sv.range(min, max);
            }
            push_real(&mut md, &mut reals, RealVar::Chan(i, q), sv);
        }
    }
    let mut bools = Vec::new();
    for (i, chname) in names.iter().enumerate() {
        for (q, suffix, text) in CHAN_BOOLS {
            let start = get_chan_bool(draft, i, q);
            md.variables.push(
                ScalarVariable::boolean(&format!("{chname}.{suffix}"), bools.len() as u32, C::Parameter, V::Fixed)
                    .start_bool(start)
                    .describe(text),
            );
            bools.push((i, q));
        }
    }
    md.variables.push(
        ScalarVariable::integer("mode", VR_MODE, C::Parameter, V::Fixed)
            .start_int(draft.mode.code() as i32)
            .range_int(0, 1)
            .describe("control law: 0 = PID (paper, section D), 1 = force law (19)-(22)"),
    );
    let ints = integer_variables(&mut md, draft, &names);
    md.clocks = sampling_clocks(draft, &reals, &ints);
    md.validate()?;
    Ok((md, Table { reals, bools, ints }))
}

/// The Integers after `mode` (value reference 0): per channel the two seeds of its sampling
/// faults and its count of lost samples.
fn integer_variables(md: &mut ModelDescription, draft: &Draft, names: &[String]) -> Vec<IntVar> {
    let mut ints = vec![IntVar::Mode];
    for (i, chname) in names.iter().enumerate() {
        let f = &draft.faults[i].sampling;
        for (var, suffix, seed) in [(IntVar::LostSeed(i), "lost_seed", f.lost_seed), (IntVar::JitterSeed(i), "jitter_seed", f.jitter_seed)] {
            md.variables.push(
                ScalarVariable::integer(&format!("{chname}.fault.{suffix}"), ints.len() as u32, C::Parameter, V::Tunable)
                    .start_int(seed as i32)
                    .range_int(0, i32::MAX)
                    .describe("seed of the fault's random stream (it starts afresh when the seed changes)"),
            );
            ints.push(var);
        }
        md.variables.push(
            ScalarVariable::integer(&format!("{chname}.samples_lost"), ints.len() as u32, C::Output, V::Discrete)
                .describe("samples lost so far (fault.lost_samples)")
                .depends_on(&[]),
        );
        ints.push(IntVar::SamplesLost(i));
    }
    ints
}

/// The FMI 3.0 clocks of the controller's sampling: one time-based periodic clock per distinct
/// offset t0 (interval T2, shift t0 mod T2), clocking the outputs (Real and the Integer count of
/// lost samples) of the channels of the bearings that sample at that offset. The FMI 2.0 description ignores them.
fn sampling_clocks(draft: &Draft, reals: &[RealVar], ints: &[IntVar]) -> Vec<Clock> {
    let mut bearing_of_channel = Vec::new();
    for (b, bearing) in draft.bearings.iter().enumerate() {
        let n = if matches!(bearing.axes, BearingAxes::Radial { .. }) { 2 } else { 1 };
        bearing_of_channel.extend(std::iter::repeat_n(b, n));
    }
    let mut clocks: Vec<(f64, Vec<usize>)> = Vec::new();
    for (b, bearing) in draft.bearings.iter().enumerate() {
        match clocks.iter_mut().find(|(t0, _)| *t0 == bearing.t0) {
            Some((_, members)) => members.push(b),
            None => clocks.push((bearing.t0, vec![b])),
        }
    }
    let vr_of = |v: RealVar| reals.iter().position(|&r| r == v).map(|i| i as u32);
    clocks
        .into_iter()
        .enumerate()
        .map(|(k, (t0, members))| {
            let names: Vec<&str> = members.iter().map(|&b| draft.bearings[b].name.as_str()).collect();
            let clocked_reals = reals
                .iter()
                .enumerate()
                .filter(|(_, v)| matches!(v, RealVar::Chan(i, q) if q.is_output() && members.contains(&bearing_of_channel[*i])))
                .map(|(vr, _)| vr as u32)
                .collect();
            let clocked_integers = ints
                .iter()
                .enumerate()
                .filter(|(_, v)| matches!(v, IntVar::SamplesLost(i) if members.contains(&bearing_of_channel[*i])))
                .map(|(vr, _)| vr as u32)
                .collect();
            Clock {
                name: format!("sampling[{}]", k + 1),
                description: format!("sample instants t0 + k T2 of {} (t0 = {} s)", names.join(", "), readable(t0)),
                interval: draft.t2,
                shift: t0.rem_euclid(draft.t2),
                interval_parameter: vr_of(RealVar::T2),
                shift_parameter: vr_of(RealVar::T0(members[0])),
                clocked_reals,
                clocked_integers,
            }
        })
        .collect()
}

/// The modelDescription of a controller configuration (what the exporter writes as XML).
pub fn model_description(cfg: &ControllerConfig, model_identifier: &str, guid: &str) -> Result<ModelDescription, DescriptionError> {
    build(&Draft::new(cfg), model_identifier, guid).map(|(md, _)| md)
}

fn get_chan_bool(d: &Draft, i: usize, q: ChanBool) -> bool {
    let f = &d.faults[i];
    match q {
        ChanBool::NoForce => f.no_force,
        ChanBool::GainChange => f.gain_change,
        ChanBool::SensorStuck => f.sensor_stuck,
        ChanBool::StuckAtValue => f.stuck_at_value,
        ChanBool::SensorBias => f.sensor_bias,
    }
}

/// Everything that evolves or can be set.
#[derive(Clone, Debug, PartialEq)]
pub struct AmbState {
    pub draft: Draft,
    pub start_time: f64,
    /// Built at fmi2ExitInitializationMode.
    pub controller: Option<Controller>,
}

/// The controller FMU model.
#[derive(Clone, Debug)]
pub struct AmbFmu {
    md: ModelDescription,
    table: Table,
    pub state: AmbState,
}

impl AmbFmu {
    /// The model for a configuration (the description's GUID is `guid`).
    pub fn new(cfg: &ControllerConfig, model_identifier: &str, guid: &str) -> Result<Self, String> {
        let draft = Draft::new(cfg);
        let (md, table) = build(&draft, model_identifier, guid).map_err(|e| e.to_string())?;
        Ok(AmbFmu { md, table, state: AmbState { draft, start_time: 0.0, controller: None } })
    }

    pub fn table(&self) -> &Table {
        &self.table
    }

    /// fmi2ExitInitializationMode without the log: validate the parameters, build the controller
    /// at the start time with the inputs set so far.
    pub fn initialize(&mut self) -> Result<(), String> {
        let cfg = self.state.draft.config().map_err(|e| e.to_string())?;
        let mut ctl = Controller::new(&cfg, self.state.start_time);
        for (i, inp) in self.state.draft.inputs.iter().enumerate() {
            ctl.set_sensor(i, inp[0]);
            ctl.set_excitation(i, inp[1]);
        }
        self.state.controller = Some(ctl);
        Ok(())
    }

    /// fmi2DoStep without the log. The first inexact sampling of each channel gives a Warning;
    /// a step that would end beyond the latest resolvable time ([`latest_time`]) terminates.
    pub fn step(&mut self, t: f64, h: f64) -> StepOutcome {
        let Some(ctl) = self.state.controller.as_mut() else {
            return StepOutcome::Error("fmi2DoStep before initialization".into());
        };
        if let Err(e) = check_start_time(t + h, ctl.t2()) {
            return StepOutcome::Terminate { message: format!("the step's end: {e}"), last_successful_time: t };
        }
        if let Err(e) = ctl.do_step(t, h) {
            return StepOutcome::Error(e.to_string());
        }
        if ctl.has_warning() {
            let msgs: Vec<String> = ctl.take_warnings().iter().map(|(i, w)| ctl.warning_message(*i, w)).collect();
            return StepOutcome::Warning(msgs.join("\n"));
        }
        StepOutcome::Ok
    }

    /// Outputs before initialization: those of a controller built from the current values.
    fn preview(&self) -> Result<Controller, String> {
        let cfg = self.state.draft.config().map_err(|e| e.to_string())?;
        Ok(Controller::new(&cfg, self.state.start_time))
    }

    #[inline]
    fn real_var(&self, vr: u32) -> Result<RealVar, String> {
        self.table.reals.get(vr as usize).copied().ok_or_else(|| no_real(vr))
    }

    /// Whether a read of `vrs` includes an output.
    fn reads_output(&self, vrs: &[u32]) -> bool {
        vrs.iter().any(|&vr| matches!(self.real_var(vr), Ok(RealVar::Chan(_, q)) if q.is_output()))
    }

    /// Reads `vrs` into `out`, the outputs those of `outputs`.
    fn read(&self, vrs: &[u32], out: &mut [f64], outputs: Option<&Controller>) -> Result<(), String> {
        for (&vr, slot) in vrs.iter().zip(out) {
            *slot = self.value(self.real_var(vr)?, outputs)?;
        }
        Ok(())
    }

    /// [`AmbFmu::read`] of the running controller `ctl`: its outputs, what a master reads every
    /// communication step, straight from the channels, anything else through [`AmbFmu::value`].
    fn read_running(&self, vrs: &[u32], out: &mut [f64], ctl: &Controller) -> Result<(), String> {
        for (&vr, slot) in vrs.iter().zip(out) {
            *slot = match self.table.reals.get(vr as usize) {
                Some(&RealVar::Chan(i, q)) if q.is_output() => output_value(ctl, i, q),
                Some(&v) => self.value(v, Some(ctl))?,
                None => return Err(no_real(vr)),
            };
        }
        Ok(())
    }

    /// [`AmbFmu::read`] before initialization: the outputs are those of the [`AmbFmu::preview`],
    /// built once for a read of outputs.
    fn read_before_initialization(&self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        let preview = if self.reads_output(vrs) { Some(self.preview()?) } else { None };
        self.read(vrs, out, preview.as_ref())
    }

    /// The value of a Real, the outputs those of `outputs` (the running controller, or before
    /// initialization the [`AmbFmu::preview`]).
    #[inline]
    fn value(&self, v: RealVar, outputs: Option<&Controller>) -> Result<f64, String> {
        let d = &self.state.draft;
        Ok(match v {
            RealVar::T2 => d.t2,
            RealVar::T0(b) => d.bearings[b].t0,
            RealVar::Chan(i, q) if q.is_output() => {
                output_value(outputs.ok_or("the outputs need a controller")?, i, q)
            }
            RealVar::Chan(i, q) => match &self.state.controller {
                Some(ctl) if q.is_gain() => {
                    let s = &ctl.channel(i).state;
                    match q {
                        ChanReal::APr => s.pid.a_pr,
                        ChanReal::BDif => s.pid.b_dif,
                        ChanReal::CInt => s.pid.c_int,
                        ChanReal::KD => s.law.k_d,
                        _ => s.law.d_d,
                    }
                }
                _ => get_chan_real(d, i, q),
            },
        })
    }

    /// Stores an input in the draft and the running controller.
    #[inline]
    fn set_input(&mut self, i: usize, q: ChanReal, value: f64) {
        let k = (q == ChanReal::IExc) as usize;
        self.state.draft.inputs[i][k] = value;
        if let Some(ctl) = self.state.controller.as_mut() {
            if k == 0 {
                ctl.set_sensor(i, value)
            } else {
                ctl.set_excitation(i, value)
            }
        }
    }

    /// Sets a parameter: a gain into the running controller (or the draft before initialization),
    /// a fixed parameter into the draft. Rarer than the inputs, so kept off their path.
    #[cold]
    fn set_parameter(&mut self, v: RealVar, value: f64) -> Result<(), String> {
        let initialized = self.state.controller.is_some();
        let d = &mut self.state.draft;
        match v {
            RealVar::T2 | RealVar::T0(_) if initialized => return Err("fixed parameter after initialization".into()),
            RealVar::T2 => d.t2 = value,
            RealVar::T0(b) => d.bearings[b].t0 = value,
            RealVar::Chan(i, q) => match q {
                _ if q.is_input() => return Err("an input, not a parameter".into()),
                _ if q.is_output() => return Err("outputs cannot be set".into()),
                _ if q.is_gain() => {
                    let (mut pid, mut law) = match &self.state.controller {
                        Some(ctl) => (ctl.channel(i).state.pid, ctl.channel(i).state.law),
                        None => (d.channel(i).pid, d.channel(i).force_law),
                    };
                    match q {
                        ChanReal::APr => pid.a_pr = value,
                        ChanReal::BDif => pid.b_dif = value,
                        ChanReal::CInt => pid.c_int = value,
                        ChanReal::KD => law.k_d = value,
                        _ => law.d_d = value,
                    }
                    match self.state.controller.as_mut() {
                        Some(ctl) => {
                            ctl.set_pid_gains(i, pid);
                            ctl.set_force_law_gains(i, law);
                        }
                        None => {
                            let c = d.channel_mut(i);
                            c.pid = pid;
                            c.force_law = law;
                        }
                    }
                }
                _ if q.is_probe() => {
                    let mut probe = d.channel(i).probe;
                    if q == ChanReal::ProbeAmplitude {
                        probe.amplitude = value;
                    } else {
                        probe.frequency = value;
                    }
                    self.set_probe(i, probe)?;
                }
                _ if q.is_sampling_fault() => {
                    let mut f = d.faults[i].sampling;
                    match q {
                        ChanReal::LostSamples => f.lost_probability = value,
                        ChanReal::TLost => f.lost_from = value,
                        ChanReal::Jitter => f.jitter_rms = value,
                        _ => f.jitter_from = value,
                    }
                    self.set_sampling_faults(i, f)?;
                }
                _ if initialized => return Err("fixed parameter after initialization".into()),
                ChanReal::I0 => d.channel_mut(i).i0 = value,
                ChanReal::Imax => d.channel_mut(i).imax = value,
                _ => {
                    let f = &mut d.faults[i];
                    match q {
                        ChanReal::TFail => f.t_fail = value,
                        ChanReal::TChange => f.t_change = value,
                        ChanReal::FaultAPr => f.pid.a_pr = value,
                        ChanReal::FaultBDif => f.pid.b_dif = value,
                        ChanReal::FaultCInt => f.pid.c_int = value,
                        ChanReal::FaultKD => f.law.k_d = value,
                        ChanReal::FaultDD => f.law.d_d = value,
                        ChanReal::TStuck => f.t_stuck = value,
                        ChanReal::StuckValue => f.stuck_value = value,
                        ChanReal::TBias => f.t_bias = value,
                        _ => f.bias = value,
                    }
                }
            },
        }
        Ok(())
    }
}

impl AmbFmu {
    /// A new sine generator of channel i: into the draft and the running controller (checked
    /// against T2 there; before initialization, at fmi2ExitInitializationMode). The two always
    /// hold the same probe, so the draft answers a read of it.
    fn set_probe(&mut self, i: usize, probe: Probe) -> Result<(), String> {
        if let Some(ctl) = self.state.controller.as_mut() {
            let name = &self.state.draft.channel_names()[i];
            probe.validate(&format!("{name}.probe"), self.state.draft.t2).map_err(|e| e.to_string())?;
            ctl.set_probe(i, probe);
        }
        self.state.draft.channel_mut(i).probe = probe;
        Ok(())
    }

    /// New sampling faults of channel i: into the draft and the running controller (its jitter
    /// checked against T2 there; before initialization, at fmi2ExitInitializationMode).
    fn set_sampling_faults(&mut self, i: usize, f: SamplingFaults) -> Result<(), String> {
        if let Some(ctl) = self.state.controller.as_mut() {
            check_jitter(&self.state.draft.channel_names()[i], f.jitter_rms, self.state.draft.t2)?;
            ctl.set_sampling_faults(i, f);
        }
        self.state.draft.faults[i].sampling = f;
        Ok(())
    }
}

/// A start time the sampler resolves with the period `t2` ([`latest_time`]), or why not.
fn check_start_time(start_time: f64, t2: f64) -> Result<(), String> {
    let latest = latest_time(t2);
    if start_time.is_finite() && start_time.abs() <= latest {
        return Ok(());
    }
    Err(format!(
        "start time {} s is beyond {} s, the latest time at which T2 = {} s is resolved (where the spacing of \
         doubles reaches the sampler's tolerance of 1e-6 T2)",
        readable(start_time),
        readable(latest),
        readable(t2)
    ))
}

/// The refusal of a reference that names no Real.
#[cold]
fn no_real(vr: u32) -> String {
    format!("no Real variable {vr}")
}

#[inline]
fn output_value(ctl: &Controller, i: usize, q: ChanReal) -> f64 {
    let o = ctl.outputs(i);
    match q {
        ChanReal::IccPlus => o.i_cc_plus,
        ChanReal::IccMinus => o.i_cc_minus,
        ChanReal::IStar => o.i_star,
        _ => o.y_used,
    }
}

impl CoSimModel for AmbFmu {
    type State = AmbState;

    /// Builds the controller of the machine file `resources/machine.toml`.
    fn instantiate(resources: &Path) -> Result<Self, String> {
        let (bytes, machine) = machine::Machine::read(&resources.join(machine::RESOURCE_FILE)).map_err(|e| e.to_string())?;
        let cfg = crate::from_machine::controller_config(&machine).map_err(|e| e.to_string())?;
        AmbFmu::new(&cfg, MODEL_IDENTIFIER, &guid(&bytes))
    }

    fn guid_of(resources: &Path) -> Result<String, String> {
        let file = resources.join(machine::RESOURCE_FILE);
        std::fs::read(&file).map(|bytes| guid(&bytes)).map_err(|e| format!("cannot read {}: {e}", file.display()))
    }

    fn description(&self) -> &ModelDescription {
        &self.md
    }

    fn setup_experiment(&mut self, start_time: f64, _stop: Option<f64>, _tol: Option<f64>) -> Result<(), String> {
        // T2 may still be set: refuse here what no T2 resolves, at initialization what this one does not.
        check_start_time(start_time, T2_RANGE.1)?;
        self.state.start_time = start_time;
        Ok(())
    }

    /// I0 < Imax per channel, the start time within the reach of T2, then every rule of
    /// [`ControllerConfig::new`].
    fn check_parameters(&self) -> Result<(), String> {
        let d = &self.state.draft;
        d.check_currents()?;
        d.check_jitter()?;
        check_start_time(self.state.start_time, d.t2)?;
        d.config().map(drop).map_err(|e| e.to_string())
    }

    /// The same machine, a start time the sampler resolves, and a controller whose channels
    /// can continue at `time`.
    fn check_state(&self, state: &AmbState, time: f64) -> Result<(), String> {
        self.state.draft.check_same_machine(&state.draft)?;
        check_start_time(state.start_time, state.draft.t2)?;
        match &state.controller {
            Some(ctl) => ctl.check_restored(time),
            None => Ok(()),
        }
    }

    fn exit_initialization_mode(&mut self, _log: &LogSink<'_>) -> Result<(), String> {
        self.initialize()
    }

    fn max_step_size(&self) -> f64 {
        MAX_SAMPLES_PER_CALL * self.state.draft.t2
    }

    fn do_step(&mut self, current_time: f64, step_size: f64, _log: &LogSink<'_>) -> StepOutcome {
        self.step(current_time, step_size)
    }

    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        let mut value = [0.0];
        self.get_reals(&[vr], &mut value)?;
        Ok(value[0])
    }

    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        match &self.state.controller {
            Some(ctl) => self.read_running(vrs, out, ctl),
            None => self.read_before_initialization(vrs, out),
        }
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        self.set_reals(&[vr], &[value]).map_err(|refused| refused.reason)
    }

    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Refused> {
        for (&vr, &value) in vrs.iter().zip(values) {
            let refused = |reason| Refused { vr, reason };
            match self.table.reals.get(vr as usize) {
                Some(&RealVar::Chan(i, q)) if q.is_input() => self.set_input(i, q, value),
                Some(&v) => self.set_parameter(v, value).map_err(refused)?,
                None => return Err(refused(no_real(vr))),
            }
        }
        Ok(())
    }

    fn get_integer(&mut self, vr: u32) -> Result<i32, String> {
        let var = self.table.ints.get(vr as usize).ok_or_else(|| format!("no Integer variable {vr}"))?;
        let f = |i: usize| &self.state.draft.faults[i].sampling;
        Ok(match *var {
            IntVar::Mode => self.state.draft.mode.code() as i32,
            IntVar::LostSeed(i) => f(i).lost_seed as i32,
            IntVar::JitterSeed(i) => f(i).jitter_seed as i32,
            IntVar::SamplesLost(i) => self.state.controller.as_ref().map_or(0, |c| c.samples_lost(i).min(i32::MAX as u64) as i32),
        })
    }

    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), String> {
        let var = *self.table.ints.get(vr as usize).ok_or_else(|| format!("no Integer variable {vr}"))?;
        let seed = u32::try_from(value).map_err(|_| format!("seed {value}: allowed 0 to {}", i32::MAX));
        match var {
            IntVar::Mode => {}
            IntVar::LostSeed(i) => {
                let f = SamplingFaults { lost_seed: seed?, ..self.state.draft.faults[i].sampling };
                return self.set_sampling_faults(i, f);
            }
            IntVar::JitterSeed(i) => {
                let f = SamplingFaults { jitter_seed: seed?, ..self.state.draft.faults[i].sampling };
                return self.set_sampling_faults(i, f);
            }
            IntVar::SamplesLost(_) => return Err("outputs cannot be set".into()),
        }
        if self.state.controller.is_some() {
            return Err("mode is fixed after initialization".into());
        }
        self.state.draft.mode = match value {
            0 => ControlMode::Pid,
            1 => ControlMode::ForceLaw,
            _ => return Err(format!("mode {value}: allowed 0 (pid) or 1 (force_law)")),
        };
        Ok(())
    }

    fn get_boolean(&mut self, vr: u32) -> Result<bool, String> {
        let &(i, q) = self.table.bools.get(vr as usize).ok_or_else(|| format!("no Boolean variable {vr}"))?;
        Ok(get_chan_bool(&self.state.draft, i, q))
    }

    fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), String> {
        let &(i, q) = self.table.bools.get(vr as usize).ok_or_else(|| format!("no Boolean variable {vr}"))?;
        if self.state.controller.is_some() {
            return Err("fault switches are fixed after initialization".into());
        }
        let f = &mut self.state.draft.faults[i];
        match q {
            ChanBool::NoForce => f.no_force = value,
            ChanBool::GainChange => f.gain_change = value,
            ChanBool::SensorStuck => f.sensor_stuck = value,
            ChanBool::StuckAtValue => f.stuck_at_value = value,
            ChanBool::SensorBias => f.sensor_bias = value,
        }
        Ok(())
    }

    fn save_state(&self) -> AmbState {
        self.state.clone()
    }

    fn restore_state(&mut self, state: &AmbState) {
        self.state = state.clone();
    }

    fn write_state(state: &AmbState, out: &mut ByteWriter) {
        state.draft.write(out);
        out.put_f64(state.start_time);
        match &state.controller {
            None => out.put_bool(false),
            Some(ctl) => {
                out.put_bool(true);
                out.put_bytes(&ctl.save_state());
            }
        }
    }

    fn read_state(input: &mut ByteReader<'_>) -> Result<AmbState, String> {
        let draft = Draft::read(input)?;
        let start_time = input.f64()?;
        check_start_time(start_time, draft.t2)?;
        let controller = if input.bool()? {
            let bytes = input.bytes()?;
            let cfg = draft.config().map_err(|e| e.to_string())?;
            let mut ctl = Controller::new(&cfg, start_time);
            ctl.restore_state(bytes).map_err(|e| e.to_string())?;
            Some(ctl)
        } else {
            None
        };
        Ok(AmbState { draft, start_time, controller })
    }
}
