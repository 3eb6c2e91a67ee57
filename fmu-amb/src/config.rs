//! Controller settings ([`ControllerConfig`]) built from plain values and validated once.
//!
//! Units are SI throughout: m, s, A, N. Names follow the paper's symbols (section D/E):
//! `t2` = T2 (sampling period), `t0` = t0 (per-bearing sampling offset), `a_pr` = A_pr (A/m),
//! `b_dif` = B_dif (A s/m), `c_int` = C_int (A/(m s)), `i0` = I0 (bias current), `imax` = Imax,
//! magnet constants `g_m`, `l0`, `s0` (G_m, L0, S0) giving C = G_m L0 S0 / 2.
//!
//! The validation errors name the offending field by its path (`bearings[1].y.imax`) and the
//! allowed range.

use std::fmt;

use fmi_slave::model_description::readable;

/// Control law of the controller (the paper's PID, section D, or force-law control, section E).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControlMode {
    /// I* = A_pr Y_{k-1} + B_dif (Y_{k-1} - Y_{k-2}) / T2 + C_int T2 (Y_{k-1} + Y_{k-2} + ...).
    Pid,
    /// Desired force F = -k_d y - d_d y' turned into a control current with (22), the inverse of (21).
    ForceLaw,
}

impl ControlMode {
    /// Integer code used for the FMU variable table (0 = pid, 1 = force_law).
    pub fn code(self) -> u64 {
        match self {
            ControlMode::Pid => 0,
            ControlMode::ForceLaw => 1,
        }
    }
}

/// PID gains of one channel (tunable during a run).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidGains {
    /// A_pr, proportional gain (A/m).
    pub a_pr: f64,
    /// B_dif, differential gain (A s/m).
    pub b_dif: f64,
    /// C_int, integral gain (A/(m s)).
    pub c_int: f64,
}

/// Desired linear force law of force-law control: F(y) = -k_d y - d_d y' (tunable during a run).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceLawGains {
    /// k_d, desired stiffness (N/m).
    pub k_d: f64,
    /// d_d, desired damping (N s/m).
    pub d_d: f64,
}

impl ForceLawGains {
    /// Zero law (no force requested).
    pub const ZERO: ForceLawGains = ForceLawGains { k_d: 0.0, d_d: 0.0 };
}

/// Magnet constants of the opposed pair of a channel. The force of one magnet carrying current I_m
/// with the rotor displaced by Y towards it is F_m = G_m (L0 S0 / 2) (I_m / (S0 - Y))^2 (paper,
/// section D), so the constant of (21) is C = G_m L0 S0 / 2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MagnetConstants {
    /// G_m, design coefficient (dimensionless).
    pub g_m: f64,
    /// L0, coil inductance with the rotor centred (H).
    pub l0: f64,
    /// S0, effective clearance of the force law (m).
    pub s0: f64,
}

impl MagnetConstants {
    /// C = G_m L0 S0 / 2 (N m^2 / A^2).
    pub fn c(&self) -> f64 {
        self.g_m * self.l0 * self.s0 / 2.0
    }
}

/// Constant feed-forward of a channel (gravity compensation of a vertical rotor on the axial AMB, or
/// of a horizontal rotor's weight on a radial axis).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FeedForward {
    None,
    /// A constant current added to I* (A). Sign: with the channel's convention a NEGATIVE value
    /// raises the current of the "+" magnet and so pushes the rotor towards +.
    Current(f64),
    /// A constant force m0 g towards + (N), with the rotor mass m0 (kg) and g (m/s^2) as given
    /// (orient the axis so that the weight acts towards -, or give g < 0). In force-law mode it is
    /// added to the desired force; in PID mode it is turned once into a current offset with (22) at
    /// y = 0 (exact at the centred position).
    Weight { m0: f64, g: f64 },
}

/// Faults of one channel (paper: failure with no force in one radial AMB axis, change of control
/// system parameters; DESIGN: a sensor stuck or biased). A fault time `t` acts from the first sample
/// instant t_k >= t (see `controller` for the exact rule); `None` = no such fault.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ChannelFaults {
    /// From the first output-update instant >= t_fail both magnets of the axis get I_cc = 0.
    pub no_force_from: Option<f64>,
    /// From the first output-update instant >= t_change the gains are replaced.
    pub gain_change: Option<GainChange>,
    /// From the first sampling instant >= t_stuck the sampled sensor value is frozen.
    pub sensor_stuck: Option<SensorStuck>,
    /// From the first sampling instant >= t_bias an offset is added to the sensor value.
    pub sensor_bias: Option<SensorBias>,
    /// Lost samples and sampling jitter (tunable during a run).
    pub sampling: SamplingFaults,
}

/// Faults of the sampling itself, each from the first sampling instant at or after its time:
/// - lost samples: each sample is lost with the probability `lost_probability` (independent
///   draws from the seeded stream `lost_seed`; 1 loses every sample); a lost sample reads the
///   previous sample again, as a DSP whose ADC result register keeps its last conversion when a
///   conversion or a sensor frame fails, the control law running on schedule with it;
/// - jitter: the sample S_k is taken at t0 + k T2 + delta_k, delta_k independent Gaussian of RMS
///   `jitter_rms` (stream `jitter_seed`), bounded to +/- T2/2 so that the instants keep their
///   order; `jitter_rms` is at most [`JITTER_MAX_FRACTION`] T2.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SamplingFaults {
    pub lost_probability: f64,
    pub lost_seed: u32,
    pub lost_from: f64,
    pub jitter_rms: f64,
    pub jitter_seed: u32,
    pub jitter_from: f64,
}

/// The largest jitter RMS as a fraction of T2: the bound +/- T2/2 on the deviations is then 5
/// RMS away, reached by 6e-7 of the samples.
pub const JITTER_MAX_FRACTION: f64 = 0.1;

impl SamplingFaults {
    /// Probability in [0, 1], times finite, jitter RMS in [0, 0.1 T2]; `p` prefixes the fields.
    pub fn validate(&self, p: &str, t2: f64) -> Result<(), ConfigError> {
        if !(0.0..=1.0).contains(&self.lost_probability) {
            return Err(bad(format!("{p}.lost_probability"), self.lost_probability, "0 <= probability <= 1"));
        }
        fault_time(&format!("{p}.lost_from"), self.lost_from)?;
        fault_time(&format!("{p}.jitter_from"), self.jitter_from)?;
        let max = JITTER_MAX_FRACTION * t2;
        if !(self.jitter_rms >= 0.0 && self.jitter_rms <= max) {
            return Err(bad(format!("{p}.jitter_rms"), self.jitter_rms, format!("0 <= jitter <= {} s (T2 / 10)", readable(max))));
        }
        Ok(())
    }
}

/// "Change of control system parameters" fault.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainChange {
    pub t_change: f64,
    pub pid: PidGains,
    pub force_law: ForceLawGains,
}

/// Sensor stuck fault. `value = None`: stuck at the value it reads at the first sampling instant
/// >= t_stuck; `Some(v)`: reads v from that instant on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorStuck {
    pub t_stuck: f64,
    pub value: Option<f64>,
}

/// Sensor bias fault: the sampled value is Y_s + offset from the first sampling instant >= t_bias.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorBias {
    pub t_bias: f64,
    pub offset: f64,
}

/// The controller's sine generator, for identification on the running machine (the ISO 14839-3
/// sensitivity, the dynamic compliance, active diagnosis): at every sampling instant t_k the
/// current `amplitude sin(2 pi frequency t_k)` (A) is added to the excitation input, so that it
/// reaches I* with the excitation's one-sample delay. Its phase is locked to the time t, so two
/// runs, or a run and its branch, carry the same sine. Off at amplitude 0 (the default).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Probe {
    /// Amplitude (A), 0 <= amplitude <= [`PROBE_MAX_AMPLITUDE`].
    pub amplitude: f64,
    /// Frequency (Hz), 0 <= frequency < 1 / (2 T2).
    pub frequency: f64,
}

/// The largest probe amplitude (A): far beyond any machine's coil currents, still refusing nonsense.
pub const PROBE_MAX_AMPLITUDE: f64 = 1e4;

impl Probe {
    pub const OFF: Probe = Probe { amplitude: 0.0, frequency: 0.0 };

    /// The generator's current at the time `t` (A).
    #[inline]
    pub fn current(&self, t: f64) -> f64 {
        if self.amplitude == 0.0 {
            0.0
        } else {
            self.amplitude * (std::f64::consts::TAU * self.frequency * t).sin()
        }
    }

    /// Amplitude in [0, 1e4] A, frequency in [0, 1/(2 T2)) Hz (below the sampling's Nyquist
    /// frequency, where a sampled sine is still that sine); `p` prefixes the fields.
    pub fn validate(&self, p: &str, t2: f64) -> Result<(), ConfigError> {
        if !(self.amplitude >= 0.0 && self.amplitude <= PROBE_MAX_AMPLITUDE) {
            return Err(bad(format!("{p}.amplitude"), self.amplitude, format!("0 <= amplitude <= {} (A)", readable(PROBE_MAX_AMPLITUDE))));
        }
        let nyquist = 0.5 / t2;
        if !(self.frequency >= 0.0 && self.frequency < nyquist) {
            return Err(bad(
                format!("{p}.frequency"),
                self.frequency,
                format!("0 <= frequency < 1 / (2 T2) = {} Hz (the Nyquist frequency of the sampling)", readable(nyquist)),
            ));
        }
        Ok(())
    }
}

/// Settings of one channel (one axis of one AMB: its opposed magnet pair).
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelConfig {
    pub pid: PidGains,
    pub force_law: ForceLawGains,
    /// I0, bias current (A), I0 >= 0.
    pub i0: f64,
    /// Imax, maximum coil current (A), Imax > I0.
    pub imax: f64,
    pub magnet: MagnetConstants,
    pub feed_forward: FeedForward,
    pub faults: ChannelFaults,
    /// The sine generator (off unless set; tunable during a run).
    pub probe: Probe,
}

/// The axes of a bearing.
#[derive(Clone, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)] // settings, built once
pub enum BearingAxes {
    /// A radial AMB: channels y and z (planes 0xy and 0xz of the paper).
    Radial { y: ChannelConfig, z: ChannelConfig },
    /// The axial AMB: one channel along the rotor axis x.
    Axial { x: ChannelConfig },
}

/// One bearing: a name, its sampling offset t0 and its channels.
#[derive(Clone, Debug, PartialEq)]
pub struct BearingConfig {
    pub name: String,
    /// t0 (s), the sampling offset of this bearing: samples at t0 + k T2, k = 0, 1, ...
    pub t0: f64,
    pub axes: BearingAxes,
}

/// Validated settings of the whole controller. Build with [`ControllerConfig::new`].
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerConfig {
    t2: f64,
    mode: ControlMode,
    bearings: Vec<BearingConfig>,
}

/// A setting out of its allowed range.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigError {
    /// Path of the field, e.g. `bearings[0].y.imax`.
    pub field: String,
    /// The value found (as text).
    pub value: String,
    /// The allowed range, in words.
    pub allowed: String,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "controller setting `{}` = {} is out of range: allowed {}", self.field, self.value, self.allowed)
    }
}

impl std::error::Error for ConfigError {}

fn err(field: impl Into<String>, value: impl fmt::Display, allowed: impl Into<String>) -> ConfigError {
    ConfigError { field: field.into(), value: value.to_string(), allowed: allowed.into() }
}

/// The error of a number, written as a person reads it.
fn bad(field: impl Into<String>, value: f64, allowed: impl Into<String>) -> ConfigError {
    err(field, readable(value), allowed)
}

fn finite(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(bad(field, v, "a finite number"))
    }
}

fn positive(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(bad(field, v, "0 < value < inf"))
    }
}

fn validate_pid(p: &str, g: &PidGains) -> Result<(), ConfigError> {
    finite(&format!("{p}.a_pr"), g.a_pr)?;
    finite(&format!("{p}.b_dif"), g.b_dif)?;
    finite(&format!("{p}.c_int"), g.c_int)
}

fn validate_law(p: &str, g: &ForceLawGains) -> Result<(), ConfigError> {
    finite(&format!("{p}.k_d"), g.k_d)?;
    finite(&format!("{p}.d_d"), g.d_d)
}

fn fault_time(field: &str, t: f64) -> Result<(), ConfigError> {
    if t.is_finite() {
        Ok(())
    } else {
        Err(bad(field, t, "a finite time (s); leave the fault out for none"))
    }
}

impl ChannelConfig {
    /// Validate this channel; `p` is the path prefix used in error messages.
    pub fn validate(&self, p: &str) -> Result<(), ConfigError> {
        validate_pid(&format!("{p}.pid"), &self.pid)?;
        validate_law(&format!("{p}.force_law"), &self.force_law)?;
        if !(self.i0.is_finite() && self.i0 >= 0.0) {
            return Err(bad(format!("{p}.i0"), self.i0, "0 <= i0 < inf (A)"));
        }
        if !(self.imax.is_finite() && self.imax > self.i0) {
            return Err(bad(format!("{p}.imax"), self.imax, format!("i0 = {} < imax < inf (A)", readable(self.i0))));
        }
        positive(&format!("{p}.magnet.g_m"), self.magnet.g_m)?;
        positive(&format!("{p}.magnet.l0"), self.magnet.l0)?;
        positive(&format!("{p}.magnet.s0"), self.magnet.s0)?;
        match self.feed_forward {
            FeedForward::None => {}
            FeedForward::Current(i) => finite(&format!("{p}.feed_forward.current"), i)?,
            FeedForward::Weight { m0, g } => {
                positive(&format!("{p}.feed_forward.m0"), m0)?;
                finite(&format!("{p}.feed_forward.g"), g)?;
            }
        }
        let f = &self.faults;
        if let Some(t) = f.no_force_from {
            fault_time(&format!("{p}.faults.no_force_from"), t)?;
        }
        if let Some(gc) = &f.gain_change {
            fault_time(&format!("{p}.faults.gain_change.t_change"), gc.t_change)?;
            validate_pid(&format!("{p}.faults.gain_change.pid"), &gc.pid)?;
            validate_law(&format!("{p}.faults.gain_change.force_law"), &gc.force_law)?;
        }
        if let Some(s) = &f.sensor_stuck {
            fault_time(&format!("{p}.faults.sensor_stuck.t_stuck"), s.t_stuck)?;
            if let Some(v) = s.value {
                finite(&format!("{p}.faults.sensor_stuck.value"), v)?;
            }
        }
        if let Some(b) = &f.sensor_bias {
            fault_time(&format!("{p}.faults.sensor_bias.t_bias"), b.t_bias)?;
            finite(&format!("{p}.faults.sensor_bias.offset"), b.offset)?;
        }
        Ok(())
    }
}

impl ControllerConfig {
    /// Validate and build: T2 > 0 finite; at least one bearing; bearing names unique, made of
    /// [A-Za-z0-9_] and starting with a letter or '_'; t0 >= 0 finite; per channel 0 <= I0 < Imax, G_m, L0, S0 > 0, finite gains,
    /// finite fault times and values.
    pub fn new(t2: f64, mode: ControlMode, bearings: Vec<BearingConfig>) -> Result<Self, ConfigError> {
        positive("t2", t2)?;
        if bearings.is_empty() {
            return Err(err("bearings", "[]", "at least one bearing"));
        }
        for (i, b) in bearings.iter().enumerate() {
            let p = format!("bearings[{i}]");
            let starts_ok = b.name.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_');
            if !starts_ok || !b.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                return Err(err(
                    format!("{p}.name"),
                    format!("{:?}", b.name),
                    "a name of [A-Za-z0-9_] starting with a letter or '_' (it prefixes FMU variable names)",
                ));
            }
            if bearings[..i].iter().any(|o| o.name == b.name) {
                return Err(err(format!("{p}.name"), format!("{:?}", b.name), "a name not used by another bearing"));
            }
            if !(b.t0.is_finite() && b.t0 >= 0.0) {
                return Err(bad(format!("{p}.t0"), b.t0, "0 <= t0 < inf (s)"));
            }
            match &b.axes {
                BearingAxes::Radial { y, z } => {
                    y.validate(&format!("{p}.y"))?;
                    z.validate(&format!("{p}.z"))?;
                    y.faults.sampling.validate(&format!("{p}.y.faults.sampling"), t2)?;
                    z.faults.sampling.validate(&format!("{p}.z.faults.sampling"), t2)?;
                    y.probe.validate(&format!("{p}.y.probe"), t2)?;
                    z.probe.validate(&format!("{p}.z.probe"), t2)?;
                }
                BearingAxes::Axial { x } => {
                    x.validate(&format!("{p}.x"))?;
                    x.faults.sampling.validate(&format!("{p}.x.faults.sampling"), t2)?;
                    x.probe.validate(&format!("{p}.x.probe"), t2)?;
                }
            }
        }
        Ok(ControllerConfig { t2, mode, bearings })
    }

    /// T2, the sampling period (s).
    pub fn t2(&self) -> f64 {
        self.t2
    }

    pub fn mode(&self) -> ControlMode {
        self.mode
    }

    pub fn bearings(&self) -> &[BearingConfig] {
        &self.bearings
    }

    /// The channels in their fixed order: for each bearing in order, y then z (radial) or x (axial).
    /// Each item: (channel name `<bearing>.<axis>`, bearing t0, settings).
    pub fn channels(&self) -> Vec<(String, f64, &ChannelConfig)> {
        let mut out = Vec::new();
        for b in &self.bearings {
            match &b.axes {
                BearingAxes::Radial { y, z } => {
                    out.push((format!("{}.y", b.name), b.t0, y));
                    out.push((format!("{}.z", b.name), b.t0, z));
                }
                BearingAxes::Axial { x } => out.push((format!("{}.x", b.name), b.t0, x)),
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn channel() -> ChannelConfig {
        ChannelConfig {
            pid: PidGains { a_pr: 1.0e4, b_dif: 5.0, c_int: 0.0 },
            force_law: ForceLawGains::ZERO,
            i0: 1.0,
            imax: 2.0,
            magnet: MagnetConstants { g_m: 1.0, l0: 0.01, s0: 3.0e-4 },
            feed_forward: FeedForward::None,
            faults: ChannelFaults::default(),
            probe: Probe::OFF,
        }
    }

    fn radial(name: &str, ch: ChannelConfig) -> BearingConfig {
        BearingConfig { name: name.into(), t0: 0.0, axes: BearingAxes::Radial { y: ch.clone(), z: ch } }
    }

    #[test]
    fn valid_config_builds_and_lists_channels_in_order() {
        let c = ControllerConfig::new(
            1e-4,
            ControlMode::Pid,
            vec![radial("top", channel()), BearingConfig { name: "ax".into(), t0: 0.0, axes: BearingAxes::Axial { x: channel() } }],
        )
        .unwrap();
        let names: Vec<String> = c.channels().into_iter().map(|c| c.0).collect();
        assert_eq!(names, ["top.y", "top.z", "ax.x"]);
    }

    #[test]
    fn errors_name_the_field_and_range() {
        let e = ControllerConfig::new(0.0, ControlMode::Pid, vec![radial("a", channel())]).unwrap_err();
        assert_eq!(e.field, "t2");
        assert!(e.to_string().contains("0 < value < inf"));

        let mut ch = channel();
        ch.imax = 0.5;
        let e = ControllerConfig::new(1e-4, ControlMode::Pid, vec![radial("a", ch)]).unwrap_err();
        assert_eq!(e.field, "bearings[0].y.imax");
        assert!(e.allowed.contains("i0 = 1 < imax"), "{}", e);

        let mut ch = channel();
        ch.i0 = -1.0;
        let e = ControllerConfig::new(1e-4, ControlMode::Pid, vec![radial("a", ch)]).unwrap_err();
        assert_eq!(e.field, "bearings[0].y.i0");

        let mut ch = channel();
        ch.magnet.s0 = 0.0;
        let e = ControllerConfig::new(1e-4, ControlMode::Pid, vec![radial("a", ch)]).unwrap_err();
        assert_eq!(e.field, "bearings[0].y.magnet.s0");

        let mut ch = channel();
        ch.pid.b_dif = f64::NAN;
        let e = ControllerConfig::new(1e-4, ControlMode::Pid, vec![radial("a", channel()), radial("b", ch)]).unwrap_err();
        assert_eq!(e.field, "bearings[1].y.pid.b_dif");

        let e = ControllerConfig::new(1e-4, ControlMode::Pid, vec![radial("a", channel()), radial("a", channel())]).unwrap_err();
        assert_eq!(e.field, "bearings[1].name");

        let mut b = radial("a", channel());
        b.t0 = -1e-5;
        let e = ControllerConfig::new(1e-4, ControlMode::Pid, vec![b]).unwrap_err();
        assert_eq!(e.field, "bearings[0].t0");

        let mut ch = channel();
        ch.faults.no_force_from = Some(f64::INFINITY);
        let e = ControllerConfig::new(1e-4, ControlMode::Pid, vec![radial("a", ch)]).unwrap_err();
        assert_eq!(e.field, "bearings[0].y.faults.no_force_from");

        let e = ControllerConfig::new(1e-4, ControlMode::Pid, vec![radial("1st", channel())]).unwrap_err();
        assert_eq!(e.field, "bearings[0].name");

        let e = ControllerConfig::new(1e-4, ControlMode::Pid, vec![]).unwrap_err();
        assert_eq!(e.field, "bearings");
    }
}
