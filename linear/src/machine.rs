//! The linear model of a machine, built from the same objects as its two FMUs: the rotor FMU's
//! plant (modal basis, modal matrices, magnets, amplifier bandwidth, sensors, bearing laws and
//! failed axes, all with the FMU's parameter values) and the controller FMU's validated
//! configuration (T2, t0, gains, faults), each after the same `--set` start values.
//!
//! Per radial axis (bearing i, plane y or z, magnet row h, sensor row r):
//! ```text
//! magnetic:  F = (k_I / L0) psi_d + (2 k_y - 2 k_I I0 / S) Y,      psi_d = psi_+ - psi_-,
//!            psi_d' = w_bw (-2 L0 I* + 2 I0 L0 Y / S - psi_d),       Y = h q,
//! ```
//! the linearisation at the bias (Y = 0, both magnets at I0) of the magnet of section D,
//! F_m = C (I_m / (S0 - Y_m))^2 with I_m = psi_m / L(Y_m), L(Y) = L0 S / (S - Y), C = G_m L0 S0 / 2,
//! k_I = 2 C I0 / S0^2, k_y = 2 C I0^2 / S0^3, and of the averaged amplifier
//! psi' = w_bw (L(Y) I_cc - psi) with I_cc = I0 -/+ I* (the sum psi_+ + psi_- decouples and is left
//! out). In steady state it gives F = ks Y - ki I* with ks = 4 C I0^2 / S0^3, ki = 4 C I0 / S0^2.
//! The three-level amplifier is represented by this averaged equivalent with the FMU's
//! `amplifier.bandwidth`, its voltage limit and dead zone are not.
//! - linear bearing mode: F = -k Y - d Y' (`<b>.k_linear`, `<b>.d_linear`);
//! - failed (`<b>.<ax>.fault.no_force` on either FMU): no force, and the channel is not in the loop.
//!
//! The rotor: (4) in both planes at the spin speed omega,
//! ```text
//! m0 a'' = -m0 Omega a + C a + (E - G) a + V b - 2 omega P b' + f_a + H^T F_y
//! m0 b'' = -m0 Omega b + C b + (E - G) b - V a + 2 omega P a' + f_b + H^T F_z
//! ```
//! with the inner damping (5)-(10) as its equivalent viscous damping in the rotating frame,
//! f_a = -d_k (a_k' + omega b_k), f_b = -d_k (b_k' - omega a_k), d_k chosen so that a harmonic
//! oscillation of mode k at its own frequency omega_k and the reference amplitude Delta_ref loses
//! the energy of the friction law per cycle: d_k = 4 r_k chi_k Delta_ref^(alpha - 1) / (pi (alpha + 1) omega_k)
//! (= m0 omega_k delta_k / pi; exact in amplitude for alpha = 1). The friction law's loss per cycle
//! does not depend on the frequency, so its viscous equivalent goes as 1 / frequency:
//! [`MachineModel::sampled_loop_at`] linearises it at another frequency per mode, which
//! [`crate::study::closed_loop_at`] sets, for each closed-loop mode, to that mode's rotating-frame
//! frequency for every basis mode (its describing function while it dominates the motion).
//!
//! The modes the rotor FMU's integrator treats quasi-statically (omega_k max_step > 2.5, typically the
//! static deformation modes; `fmu_rotor::plant::linear_flow`) are condensed the same way:
//! m0 Omega_k q_k equals the position-dependent forces on them (without their gyroscopic and inner
//! damping terms, which the FMU leaves out too). [`Options::condense`] = false keeps every mode
//! dynamic (the modal model itself).
//!
//! Sensors: T1 Ys' + Ys = r q per controlled channel (Ys = r q for T1 = 0). The controller channels
//! follow [`crate::sampled`]; force-law control (21)-(22) enters as its linearisation at the bias,
//! I* = ((k_d + ks) Y + d_d Y') / ki with Y' the controller's difference (Y_{k-1} - Y_{k-2}) / T2: the
//! PID gains A_pr = (k_d + ks) / ki, B_dif = d_d / ki. A gain-change fault counts with its new gains; a
//! stuck sensor opens its channel (zero gains). The axial bearings are decoupled from the lateral
//! motion in the linear model and left out.

use crate::plant::{ContinuousPlant, Ports, RotorLayout};
use crate::sampled::{SampledChannel, SampledLoop};
use fmi_slave::CoSimModel;
use fmu_amb::config::{BearingAxes, BearingConfig, ChannelConfig, ControlMode, ControllerConfig, PidGains};
use fmu_amb::controller::MagnetPair;
use fmu_amb::fmu::AmbFmu;
use fmu_rotor::plant::linear_flow::QUASI_STATIC;
use fmu_rotor::plant::{BearingLaw, Plant};
use fmu_rotor::RotorFmu;
use machine::Machine;
use nalgebra::DMatrix;

/// A start value for the FMUs (`--set VAR=VALUE`).
#[derive(Clone, Debug, PartialEq)]
pub enum SettingValue {
    Real(f64),
    Flag(bool),
}

/// Options of the linear model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Condense the modes the rotor FMU integrates quasi-statically (default true).
    pub condense: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options { condense: true }
    }
}

/// What a radial axis does in the analysed configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AxisRole {
    /// Magnets under the controller: the index of its channel in the loop.
    Controlled(usize),
    Linear { stiffness: f64, damping: f64 },
    Failed,
}

/// A machine's linear model: everything but the spin speed fixed.
#[derive(Clone, Debug)]
pub struct MachineModel {
    pub machine: Machine,
    pub plant: Plant,
    pub controller: ControllerConfig,
    /// Per radial axis (2 per bearing: y, z): its name and role.
    pub axes: Vec<(String, AxisRole)>,
    /// The controlled channels, in loop order.
    pub channels: Vec<SampledChannel>,
    pub options: Options,
}

/// The first error of a setting or of the machine, as text naming what is wrong.
pub type BuildError = String;

/// Sets `name` on `fmu` (the `which` FMU) when it has such a variable, by its type; Ok(false) when
/// it has none.
fn apply<M: CoSimModel>(fmu: &mut M, which: &str, name: &str, value: &SettingValue) -> Result<bool, BuildError> {
    use fmi_slave::model_description::VariableKind;
    let Some(var) = fmu.description().variables.iter().find(|v| v.name == name) else {
        return Ok(false);
    };
    let vr = var.value_reference;
    let refused = |e: String| format!("--set {name}: the {which} FMU refuses it: {e}");
    match (&var.kind, value) {
        (VariableKind::Real { .. }, SettingValue::Real(v)) => fmu.set_real(vr, *v).map_err(refused)?,
        (VariableKind::Integer { .. }, SettingValue::Real(v)) if v.fract() == 0.0 && v.abs() <= i32::MAX as f64 => {
            fmu.set_integer(vr, *v as i32).map_err(refused)?
        }
        (VariableKind::Boolean { .. }, SettingValue::Flag(b)) => fmu.set_boolean(vr, *b).map_err(refused)?,
        (VariableKind::Integer { .. }, _) => return Err(format!("--set {name}=<value>: {name} is an Integer, expected a whole number")),
        (VariableKind::Boolean { .. }, _) => return Err(format!("--set {name}=<value>: {name} is a Boolean, expected true or false")),
        (VariableKind::Real { .. }, _) => return Err(format!("--set {name}=<value>: {name} is a Real, expected a number")),
        _ => return Err(format!("--set {name}: not a Real, Integer or Boolean variable")),
    }
    Ok(true)
}

/// The fault parameters the linear model represents (module docs): a failed axis, a gain change,
/// a stuck sensor, a sensor bias (which moves only the operating point). Every other fault
/// (`<c>.fault.*`, `crack.*`, `<j>.misalignment.*`) is nonlinear, random or a new operating point.
const LINEAR_FAULTS: [&str; 16] = [
    "no_force", "t_fail", "gain_change", "t_change", "A_pr", "B_dif", "C_int", "k_d", "d_d", "sensor_stuck", "t_stuck",
    "stuck_at_value", "stuck_value", "sensor_bias", "t_bias", "bias",
];

/// Parameters that only qualify another fault's switch or size (a limit's value, a phase).
const QUALIFIERS: [&str; 3] = ["current_limit", "runout_phase", "runout_2x_phase"];

/// A fault the linear model does not represent, set to other than its no-fault value: its
/// description (what the analysis would leave out). A time, seed, phase, limit value or model
/// switch of such a fault alone changes nothing and passes.
fn unmodelled_fault(name: &str, value: &SettingValue) -> Option<&'static str> {
    let what = if let Some((_, suffix)) = name.split_once(".fault.") {
        if LINEAR_FAULTS.contains(&suffix) || QUALIFIERS.contains(&suffix) || suffix.starts_with("t_") || suffix.ends_with("_seed") {
            return None;
        }
        match suffix {
            "coil_plus_lost" | "coil_minus_lost" => "a lost coil (a new bias point of the axis)",
            "supply_factor" | "current_limited" => "the amplifier's voltage and current limits (saturations)",
            "offset_y" | "offset_z" => "a rub (retainer contact)",
            "lost_samples" | "jitter" => "random sampling faults",
            _ => "sensor noise, drift, runout or a dead sensor (signals beside the loop's linear dynamics)",
        }
    } else if name == "crack.depth" {
        "a breathing crack (a stiffness that varies with the rotation angle)"
    } else if name.contains(".misalignment.") && !name.ends_with(".universal_joint") && !name.ends_with(".t_onset") {
        "a misalignment (static loads and a 2x couple)"
    } else {
        return None;
    };
    let neutral = match (name.rsplit('.').next(), value) {
        (Some("supply_factor"), SettingValue::Real(v)) => *v == 1.0,
        (_, SettingValue::Real(v)) => *v == 0.0,
        (_, SettingValue::Flag(b)) => !*b,
    };
    (!neutral).then_some(what)
}

/// The bias point of every channel: 0 <= I0 < Imax, the error naming the bearing.
fn check_bias(bearings: &[BearingConfig]) -> Result<(), BuildError> {
    for b in bearings {
        let channels: Vec<(&str, &ChannelConfig)> = match &b.axes {
            BearingAxes::Radial { y, z } => vec![("y", y), ("z", z)],
            BearingAxes::Axial { x } => vec![("x", x)],
        };
        for (axis, ch) in channels {
            if !(ch.i0 >= 0.0 && ch.i0 < ch.imax) {
                return Err(format!(
                    "bearing `{}`: the bias point does not exist: {}.{axis}.I0 = {} A must satisfy 0 <= I0 < Imax = {} A",
                    b.name, b.name, ch.i0, ch.imax
                ));
            }
        }
    }
    Ok(())
}

/// The gains a channel acts with in the analysed configuration (after a gain-change fault; force
/// law as its equivalent PID; zero for a stuck sensor).
fn effective_gains(ch: &ChannelConfig, mode: ControlMode, stuck: bool) -> PidGains {
    if stuck || ch.faults.sensor_stuck.is_some() {
        return PidGains { a_pr: 0.0, b_dif: 0.0, c_int: 0.0 };
    }
    let (pid, law) = match &ch.faults.gain_change {
        Some(g) => (g.pid, g.force_law),
        None => (ch.pid, ch.force_law),
    };
    match mode {
        ControlMode::Pid => pid,
        ControlMode::ForceLaw => {
            let pair = MagnetPair::new(ch.magnet.g_m, ch.magnet.l0, ch.magnet.s0, ch.i0, ch.imax);
            PidGains { a_pr: (law.k_d + pair.ks()) / pair.ki(), b_dif: law.d_d / pair.ki(), c_int: 0.0 }
        }
    }
}

impl MachineModel {
    /// The model of a machine file's text with the FMUs' start values `settings`.
    pub fn new(machine_toml: &[u8], settings: &[(String, SettingValue)], options: Options) -> Result<MachineModel, BuildError> {
        let machine = Machine::from_bytes(machine_toml).map_err(|e| e.to_string())?;
        let mut rotor = RotorFmu::from_machine_file(machine_toml)?;
        let base = fmu_amb::from_machine::controller_config(&machine).map_err(|e| e.to_string())?;
        let mut amb = AmbFmu::new(&base, fmu_amb::fmu::MODEL_IDENTIFIER, "linear-analysis")?;
        for (name, value) in settings {
            if let Some(what) = unmodelled_fault(name, value) {
                return Err(format!("--set {name}: the linear analysis does not model {what}; co-simulate the FMUs for it (scripts/scenario, scripts/campaign)"));
            }
            let known = apply(&mut rotor, "rotor", name, value)? | apply(&mut amb, "controller", name, value)?;
            if !known {
                return Err(format!("--set {name}: neither FMU of {} has a variable of that name", machine.name));
            }
        }
        check_bias(&amb.state.draft.bearings)?;
        let controller = amb.state.draft.config().map_err(|e| e.to_string())?;
        rotor.initialize()?;
        let plant = rotor.plant().clone();
        let stuck = rotor.state().config.sensor_stuck.clone();
        let linear_damping = rotor.state().tunables.linear_damping.clone();
        let mut axes = Vec::new();
        let mut channels = Vec::new();
        let controller_channels = controller.channels();
        for (i, bearing) in plant.radial.iter().enumerate() {
            for (p, ax) in ["y", "z"].iter().enumerate() {
                let axis = 2 * i + p;
                let name = format!("{}.{ax}", bearing.name);
                let (ch_name, t0, ch) = &controller_channels[axis];
                debug_assert_eq!(ch_name, &name);
                let failed = plant.settings.axis_failure[axis].is_some() || ch.faults.no_force_from.is_some();
                let role = match (&plant.settings.laws[i], failed) {
                    (_, true) => AxisRole::Failed,
                    (BearingLaw::Linear { stiffness }, false) => AxisRole::Linear { stiffness: *stiffness, damping: linear_damping[i] },
                    (BearingLaw::Magnetic, false) => {
                        channels.push(SampledChannel { name: name.clone(), t0: *t0, gains: effective_gains(ch, controller.mode(), stuck[axis]) });
                        AxisRole::Controlled(channels.len() - 1)
                    }
                };
                axes.push((name, role));
            }
        }
        if axes.iter().all(|(_, r)| *r == AxisRole::Failed) {
            return Err(format!("{}: every radial axis has failed: there is no closed loop to analyse", machine.name));
        }
        Ok(MachineModel { machine, plant, controller, axes, channels, options })
    }

    /// T2 (s).
    pub fn t2(&self) -> f64 {
        self.controller.t2()
    }

    /// The sampled loop at the spin speed `omega` (rad/s), the inner damping of each mode
    /// linearised at its own basis frequency omega_k.
    pub fn sampled_loop(&self, omega: f64) -> SampledLoop {
        self.sampled_loop_at(omega, None)
    }

    /// The sampled loop with the inner damping of mode k linearised at the rotating-frame
    /// frequency `frequencies[k]` (rad/s) instead of omega_k.
    pub fn sampled_loop_at(&self, omega: f64, frequencies: Option<&[f64]>) -> SampledLoop {
        self.sampled_loop_with_inner_damping(omega, &self.inner_damping(frequencies))
    }

    /// The sampled loop with the inner damping's viscous equivalent d_k of the module docs given
    /// per basis mode.
    pub fn sampled_loop_with_inner_damping(&self, omega: f64, d: &[f64]) -> SampledLoop {
        SampledLoop::new(Assembly::new(self, omega, d).condensed(self), self.channels.clone(), self.t2())
    }

    /// The indices of the basis modes kept dynamic.
    pub fn dynamic_modes(&self) -> Vec<usize> {
        let limit = QUASI_STATIC / self.plant.settings.max_step;
        (0..self.plant.modes).filter(|&k| !self.options.condense || self.plant.omega[k] <= limit).collect()
    }

    /// The continuous plant at the spin speed `omega` (rad/s), see the module docs.
    pub fn continuous_plant(&self, omega: f64) -> ContinuousPlant {
        Assembly::new(self, omega, &self.inner_damping(None)).condensed(self)
    }

    /// d_k of the module docs for every basis mode, at the frequencies `at` (rad/s; default omega_k):
    /// g_k / w, g_k of [`MachineModel::inner_damping_numerators`].
    pub fn inner_damping(&self, at: Option<&[f64]>) -> Vec<f64> {
        let g = self.inner_damping_numerators();
        (0..self.plant.modes)
            .map(|j| {
                let w = at.map_or(self.plant.omega[j], |f| f[j]);
                if w > 0.0 { g[j] / w } else { 0.0 }
            })
            .collect()
    }

    /// g_k = 4 r_k chi_k Delta_ref^(alpha - 1) / (pi (alpha + 1)) for every basis mode, the
    /// numerator of the viscous equivalent d_k = g_k / w of the friction law at the frequency w
    /// (module docs; zero for a mode of zero frequency and without inner damping).
    pub fn inner_damping_numerators(&self) -> Vec<f64> {
        let k = self.plant.modes;
        let Some(d) = &self.plant.inner_damping else { return vec![0.0; k] };
        let reference = self.machine.inner_damping.reference_amplitude;
        (0..k)
            .map(|j| {
                if self.plant.omega[j] > 0.0 {
                    4.0 * d.coefficient[j] * reference.powf(d.alpha - 1.0) / (std::f64::consts::PI * (d.alpha + 1.0))
                } else {
                    0.0
                }
            })
            .collect()
    }
}

/// The magnet pair of a controlled axis, linearised (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearMagnets {
    /// dF/dpsi_d = k_I / L0 (N/Wb).
    pub flux_gain: f64,
    /// dF/dY at constant flux, 2 k_y - 2 k_I I0 / S (N/m).
    pub stiffness_at_flux: f64,
    /// dpsi_d'/dI* = -2 L0 w_bw and dpsi_d'/dY = 2 I0 L0 w_bw / S.
    pub command_gain: f64,
    pub position_gain: f64,
    pub bandwidth: f64,
}

impl LinearMagnets {
    pub fn of(magnet: &fmu_rotor::plant::magnet::Magnet, i0: f64, bandwidth: f64) -> LinearMagnets {
        let c = magnet.force_constant();
        let k_i = 2.0 * c * i0 / (magnet.s0 * magnet.s0);
        let k_y = 2.0 * c * i0 * i0 / magnet.s0.powi(3);
        LinearMagnets {
            flux_gain: k_i / magnet.l0,
            stiffness_at_flux: 2.0 * k_y - 2.0 * k_i * i0 / magnet.s,
            command_gain: -2.0 * magnet.l0 * bandwidth,
            position_gain: 2.0 * i0 * magnet.l0 * bandwidth / magnet.s,
            bandwidth,
        }
    }

    /// The steady-state (ks, ki) of F = ks Y - ki I*.
    pub fn steady_state(&self) -> (f64, f64) {
        let ks = self.stiffness_at_flux + self.flux_gain * self.position_gain / self.bandwidth;
        let ki = -self.flux_gain * self.command_gain / self.bandwidth;
        (ks, ki)
    }
}

/// The full (uncondensed) equations: m0 v' = kq q + dv v + fw w + pf f, w' = wq q + ww w + wu i,
/// q = [a; b], v = [a'; b'], w = [psi_d of each controlled axis; Ys of each lagging sensor].
struct Assembly {
    m0: f64,
    kq: DMatrix<f64>,
    dv: DMatrix<f64>,
    fw: DMatrix<f64>,
    pf: DMatrix<f64>,
    wq: DMatrix<f64>,
    ww: DMatrix<f64>,
    wu: DMatrix<f64>,
    /// Sensor signal of each channel: from q (no lag) or the index of its lag state in w.
    sensor_q: DMatrix<f64>,
    sensor_w: DMatrix<f64>,
    /// Displacement at each axis's magnet section from q.
    displacement_q: DMatrix<f64>,
    /// Rows (of q) that get the gyroscopic and inner damping terms only when dynamic.
    rotating_kq: DMatrix<f64>,
    rotating_dv: DMatrix<f64>,
}

impl Assembly {
    fn new(model: &MachineModel, omega: f64, inner_damping: &[f64]) -> Assembly {
        let p = &model.plant;
        let k = p.modes;
        let n = 2 * k;
        let m0 = p.modal_mass;
        let axes = model.axes.len();
        let controlled: Vec<(usize, usize)> =
            model.axes.iter().enumerate().filter_map(|(a, (_, r))| if let AxisRole::Controlled(c) = r { Some((a, *c)) } else { None }).collect();
        let channels = model.channels.len();
        let lags: Vec<usize> = (0..channels).filter(|&c| sensor_lag(model, c) > 0.0).collect();
        let nw = channels + lags.len();
        let mut kq = DMatrix::<f64>::zeros(n, n);
        let mut dv = DMatrix::<f64>::zeros(n, n);
        let mut rotating_kq = DMatrix::<f64>::zeros(n, n);
        let mut rotating_dv = DMatrix::<f64>::zeros(n, n);
        for plane in 0..2 {
            let o = plane * k;
            for i in 0..k {
                kq[(o + i, o + i)] -= m0 * p.omega[i] * p.omega[i];
                for j in 0..k {
                    kq[(o + i, o + j)] += p.support_return.data[i * k + j];
                    if let Some(c) = &p.coupling {
                        kq[(o + i, o + j)] += c.data[i * k + j];
                    }
                }
            }
        }
        if let Some(v) = &p.circulation {
            for i in 0..k {
                for j in 0..k {
                    kq[(i, k + j)] += v.data[i * k + j];
                    kq[(k + i, j)] -= v.data[i * k + j];
                }
            }
        }
        for i in 0..k {
            for j in 0..k {
                let g = 2.0 * omega * p.gyroscopic.data[i * k + j];
                rotating_dv[(i, k + j)] -= g;
                rotating_dv[(k + i, j)] += g;
            }
        }
        for (i, d) in inner_damping.iter().enumerate() {
            rotating_dv[(i, i)] -= d;
            rotating_dv[(k + i, k + i)] -= d;
            rotating_kq[(i, k + i)] -= d * omega;
            rotating_kq[(k + i, i)] += d * omega;
        }
        let mut fw = DMatrix::<f64>::zeros(n, nw);
        let mut pf = DMatrix::<f64>::zeros(n, axes);
        let mut wq = DMatrix::<f64>::zeros(nw, n);
        let mut ww = DMatrix::<f64>::zeros(nw, nw);
        let mut wu = DMatrix::<f64>::zeros(nw, channels);
        let mut displacement_q = DMatrix::<f64>::zeros(axes, n);
        for (a, (_, role)) in model.axes.iter().enumerate() {
            let (bearing, o) = (&p.radial[a / 2], (a % 2) * k);
            let h = &bearing.row;
            for j in 0..k {
                displacement_q[(a, o + j)] = h[j];
                pf[(o + j, a)] = h[j];
            }
            let outer = |m: &mut DMatrix<f64>, s: f64| {
                for i in 0..k {
                    for j in 0..k {
                        m[(o + i, o + j)] += s * h[i] * h[j];
                    }
                }
            };
            match *role {
                AxisRole::Failed => {}
                AxisRole::Linear { stiffness, damping } => {
                    outer(&mut kq, -stiffness);
                    outer(&mut dv, -damping);
                }
                AxisRole::Controlled(c) => {
                    let lin = LinearMagnets::of(&bearing.magnet, bearing.bias, p.settings.amplifier_bandwidth);
                    outer(&mut kq, lin.stiffness_at_flux);
                    for j in 0..k {
                        fw[(o + j, c)] = lin.flux_gain * h[j];
                        wq[(c, o + j)] = lin.position_gain * h[j];
                    }
                    ww[(c, c)] = -lin.bandwidth;
                    wu[(c, c)] = lin.command_gain;
                }
            }
        }
        let mut sensor_q = DMatrix::<f64>::zeros(channels, n);
        let mut sensor_w = DMatrix::<f64>::zeros(channels, nw);
        for &(a, c) in &controlled {
            let (r, o) = (&p.sensors[a / 2].row, (a % 2) * k);
            match lags.iter().position(|&l| l == c) {
                Some(l) => {
                    let iw = channels + l;
                    let t1 = sensor_lag(model, c);
                    for j in 0..k {
                        wq[(iw, o + j)] = r[j] / t1;
                    }
                    ww[(iw, iw)] = -1.0 / t1;
                    sensor_w[(c, iw)] = 1.0;
                }
                None => {
                    for j in 0..k {
                        sensor_q[(c, o + j)] = r[j];
                    }
                }
            }
        }
        Assembly { m0, kq, dv, fw, pf, wq, ww, wu, sensor_q, sensor_w, displacement_q, rotating_kq, rotating_dv }
    }

    /// The state space over [q_D, v_D, w] with the quasi-static modes S condensed:
    /// 0 = kq[S, :] q + dv[S, D] v_D + fw[S, :] w + pf[S, :] f.
    fn condensed(self, model: &MachineModel) -> ContinuousPlant {
        let k = model.plant.modes;
        let dynamic = model.dynamic_modes();
        let d_rows: Vec<usize> = dynamic.iter().copied().chain(dynamic.iter().map(|j| k + j)).collect();
        let s_rows: Vec<usize> = (0..2 * k).filter(|i| !d_rows.contains(i)).collect();
        let (nd, nw, axes, channels) = (d_rows.len(), self.fw.ncols(), self.pf.ncols(), self.wu.ncols());
        let nx = 2 * nd + nw;
        // q = pi_x x + pi_f f.
        let mut pi_x = DMatrix::<f64>::zeros(2 * k, nx);
        let mut pi_f = DMatrix::<f64>::zeros(2 * k, axes);
        for (r, &i) in d_rows.iter().enumerate() {
            pi_x[(i, r)] = 1.0;
        }
        if !s_rows.is_empty() {
            let kss = self.kq.select_rows(&s_rows).select_columns(&s_rows);
            let mut rhs = DMatrix::<f64>::zeros(s_rows.len(), nx + axes);
            rhs.view_mut((0, 0), (s_rows.len(), nd)).copy_from(&self.kq.select_rows(&s_rows).select_columns(&d_rows));
            rhs.view_mut((0, nd), (s_rows.len(), nd)).copy_from(&self.dv.select_rows(&s_rows).select_columns(&d_rows));
            rhs.view_mut((0, 2 * nd), (s_rows.len(), nw)).copy_from(&self.fw.select_rows(&s_rows));
            rhs.view_mut((0, nx), (s_rows.len(), axes)).copy_from(&self.pf.select_rows(&s_rows));
            let t = -kss.lu().solve(&rhs).expect("the quasi-static modes' stiffness m0 Omega_S dominates and is regular");
            for (r, &i) in s_rows.iter().enumerate() {
                pi_x.row_mut(i).copy_from(&t.view((r, 0), (1, nx)));
                pi_f.row_mut(i).copy_from(&t.view((r, nx), (1, axes)));
            }
        }
        let kq_d = (&self.kq + &self.rotating_kq).select_rows(&d_rows);
        let dv_dd = (&self.dv + &self.rotating_dv).select_rows(&d_rows).select_columns(&d_rows);
        let mut a = DMatrix::<f64>::zeros(nx, nx);
        for r in 0..nd {
            a[(r, nd + r)] = 1.0;
        }
        let mut accel = &kq_d * &pi_x;
        accel.view_mut((0, nd), (nd, nd)).zip_apply(&dv_dd, |x, y| *x += y);
        accel.view_mut((0, 2 * nd), (nd, nw)).zip_apply(&self.fw.select_rows(&d_rows), |x, y| *x += y);
        a.view_mut((nd, 0), (nd, nx)).copy_from(&(accel / self.m0));
        let mut w_rows = &self.wq * &pi_x;
        w_rows.view_mut((0, 2 * nd), (nw, nw)).zip_apply(&self.ww, |x, y| *x += y);
        a.view_mut((2 * nd, 0), (nw, nx)).copy_from(&w_rows);
        let mut b = DMatrix::<f64>::zeros(nx, channels);
        b.view_mut((2 * nd, 0), (nw, channels)).copy_from(&self.wu);
        let mut sensor = &self.sensor_q * &pi_x;
        sensor.view_mut((0, 2 * nd), (channels, nw)).zip_apply(&self.sensor_w, |x, y| *x += y);
        let mut force = DMatrix::<f64>::zeros(nx, axes);
        force.view_mut((nd, 0), (nd, axes)).copy_from(&((&kq_d * &pi_f + self.pf.select_rows(&d_rows)) / self.m0));
        force.view_mut((2 * nd, 0), (nw, axes)).copy_from(&(&self.wq * &pi_f));
        let ports = Ports {
            names: model.axes.iter().map(|(n, _)| n.clone()).collect(),
            force,
            displacement: &self.displacement_q * &pi_x,
            displacement_direct: &self.displacement_q * &pi_f,
            sensor_direct: &self.sensor_q * &pi_f,
        };
        let layout = RotorLayout { modes: dynamic.iter().map(|&j| (j, model.plant.omega[j])).collect() };
        ContinuousPlant { a, b, sensor, layout: Some(layout), ports: Some(ports) }
    }
}

/// The sensor lag T1 of controlled channel c.
fn sensor_lag(model: &MachineModel, c: usize) -> f64 {
    let axis = model.axes.iter().position(|(_, r)| *r == AxisRole::Controlled(c)).expect("every channel has its axis");
    model.plant.sensors[axis / 2].lag
}
