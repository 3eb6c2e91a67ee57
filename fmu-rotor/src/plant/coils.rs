//! The coils, their amplifiers and the sensors over one mechanical step [t0, t1], on the
//! amplifiers' own clocks (see [`super::integrator`] for where this sits in the splitting).
//!
//! The rotor displacement towards each magnet is held at its value before the drift (the first
//! half step) or after it (the second). Between two events (a clock tick of some amplifier, or the
//! half step's end) the voltage holds and dPsi/dt = U - R Psi / L is integrated exactly; at each tick of a bearing's clock its magnets' switching law acts on the
//! current I = Psi / L at that instant and on the command (delayed by the amplifier's delay).
//! The averaged amplifier (ideal current tracking with bandwidth w_bw and a voltage limit) is
//! integrated exactly too: unsaturated, dPsi/dt = w_bw (L I_cc - Psi); saturated, U = +/-Umax.
//! The coil current cannot reverse: the flux stops at zero.

use super::amplifier::{Amplifier, Level};
use super::integrator::{Hold, Work};
use super::{Inputs, Plant, State};
use std::ops::Range;

/// exp(-x) for the small x of a coil over one clock tick (R dt / L ~ 1e-3): the (2, 2) Padé
/// approximant, relative error below 2e-13 for x < 0.01; the library exp beyond.
fn decay(x: f64) -> f64 {
    if x < 0.01 {
        let x2 = x * x / 12.0;
        (1.0 - 0.5 * x + x2) / (1.0 + 0.5 * x + x2)
    } else {
        (-x).exp()
    }
}

/// The voltage magnet m's amplifier applies with the rotor displaced by y towards it.
pub fn voltage(p: &Plant, s: &State, inp: &Inputs, m: usize, y: f64) -> f64 {
    amplifier_voltage(p, s, inp, m, p.magnet(m).0.inductance(y))
}

/// The voltage magnet m's amplifier applies with the coil's inductance L: its level (switching),
/// or R I + L w_bw (I_cc - I) within the voltage limit (averaged; no limit without an amplifier).
fn amplifier_voltage(p: &Plant, s: &State, inp: &Inputs, m: usize, inductance: f64) -> f64 {
    let (magnet, amp, _) = p.magnet(m);
    let current = s.flux[m] / inductance;
    let command = inp.current_command[m];
    let bandwidth = p.settings.amplifier_bandwidth;
    match amp {
        Some(a) if !p.settings.averaged_amplifier => a.voltage(s.level[m]),
        Some(a) => a.averaged_voltage(magnet.resistance, inductance, bandwidth, current, command),
        None => magnet.resistance * current + inductance * bandwidth * (command - current),
    }
}

/// Advances every coil from t0 to t1 with the rotor at its recorded start or end position, and
/// records each magnet's mean force over the interval (trapezoidal in the flux between events)
/// for the mechanical step: with the flux as state a magnet's force at constant flux does not
/// depend on the gap, so the force must follow the flux the coil had during the interval, at the
/// position it was held at. With the rotor held the coils do not interact: the magnets of each
/// bearing run together through the ticks of their amplifier's clock.
pub fn advance(p: &Plant, s: &mut State, inp: &Inputs, t0: f64, duration: f64, hold: Hold, w: &mut Work) {
    let t1 = t0 + duration;
    let switching = !p.settings.averaged_amplifier;
    for (bearing, period) in p.clocks.iter().enumerate() {
        if p.settings.laws.get(bearing).is_some_and(|law| matches!(law, super::BearingLaw::Linear { .. })) {
            continue; // a radial bearing in the linear mode: its magnets take no part
        }
        let magnets = p.bearing_magnets(bearing);
        for m in magnets.clone() {
            w.coil[m] = HeldCoil::new(p.magnet(m).0, held(w, hold, m));
        }
        match (*period, p.magnet(magnets.start).1) {
            (Some(period), Some(amp)) if switching => advance_clocked(amp, s, inp, bearing, magnets, period, t0, t1, w),
            _ => {
                let relaxation = w.relaxation.of(p.settings.amplifier_bandwidth, duration);
                for m in magnets {
                    advance_continuous(p, s, inp, m, duration, &relaxation, w);
                }
            }
        }
    }
}

/// A coil with the rotor held at one position over a half step: its inductance and the factors
/// of its flux update and force.
#[derive(Clone, Copy, Debug, Default)]
pub struct HeldCoil {
    inductance: f64,
    inverse_inductance: f64,
    /// R / L (1/s).
    rate: f64,
    /// F = k Psi^2: with I = Psi / L, F = C (Psi / (L (S0 - y)))^2.
    force_coefficient: f64,
}

impl HeldCoil {
    fn new(magnet: &super::magnet::Magnet, y: f64) -> HeldCoil {
        let inductance = magnet.inductance(y);
        let inverse_inductance = 1.0 / inductance;
        HeldCoil {
            inductance,
            inverse_inductance,
            rate: magnet.resistance * inverse_inductance,
            force_coefficient: magnet.force(inverse_inductance, y),
        }
    }

    fn force(&self, flux: f64) -> f64 {
        self.force_coefficient * flux * flux
    }

    /// The exact flux update over dt under a held voltage.
    fn update(&self, dt: f64) -> FluxUpdate {
        FluxUpdate::of(self.rate, dt)
    }
}

/// Psi(t + dt) = d Psi(t) + g U for dPsi/dt = U - (R / L) Psi with U held: d = exp(-R dt / L),
/// g = (1 - d) L / R.
#[derive(Clone, Copy, Debug, Default)]
struct FluxUpdate {
    decay: f64,
    gain: f64,
}

impl FluxUpdate {
    /// The update over dt of a coil with R / L = `rate`.
    fn of(rate: f64, dt: f64) -> FluxUpdate {
        let decay = decay(rate * dt);
        FluxUpdate { decay, gain: (1.0 - decay) / rate }
    }

    /// The flux after the update under the voltage u; the current cannot reverse.
    fn apply(&self, flux: f64, u: f64) -> f64 {
        (flux * self.decay + u * self.gain).max(0.0)
    }
}

/// The displacement towards magnet m that the coils see.
fn held(w: &Work, hold: Hold, m: usize) -> f64 {
    match hold {
        Hold::Start => w.magnet_start[m],
        Hold::End => w.magnet_end[m],
    }
}

/// The magnets of one bearing through the ticks of their amplifier's clock (period `period`)
/// from t0 to t1: each level's voltage holds between ticks; at each tick the switching law acts
/// on the current then. Times within 1e-6 periods count as equal (the master's time, a sum of
/// step sizes, drifts from the clock's grid by round-off): a tick that close to t1 falls on t1,
/// with no sliver after it. Compiled also for AVX2 (chosen at run time), where a bearing's four
/// magnets fill one vector register; the arithmetic is the same, so are the results.
#[allow(clippy::too_many_arguments)]
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn advance_clocked(amp: &Amplifier, s: &mut State, inp: &Inputs, bearing: usize, magnets: Range<usize>, period: f64, t0: f64, t1: f64, w: &mut Work) {
    let mut bank = ClockedBank::load(amp, &w.coil[magnets.clone()], s, inp, magnets.clone(), period);
    let snap = 1e-6 * period;
    let mut ticks = s.ticks[bearing];
    let mut t = t0;
    loop {
        let due = (ticks + 1) as f64 * period;
        let next = if (due - t1).abs() <= snap { t1 } else { t1.min(due) }.max(t);
        if next > t {
            let dt = next - t;
            if (dt - period).abs() <= snap {
                bank.hold_whole_tick();
            } else {
                bank.hold(dt);
            }
        }
        t = next;
        if t >= due - snap {
            ticks += 1;
            if amp.delay_ticks > 0 {
                for (k, m) in magnets.clone().enumerate() {
                    bank.command[k] = delayed_command(&mut s.delayed[m], inp.current_command[m], ticks);
                }
            }
            bank.switch(amp);
        }
        if next >= t1 {
            break;
        }
    }
    s.ticks[bearing] = ticks;
    bank.store(s, magnets, t1 - t0, w);
}

/// The most magnets one bearing has (the four of a radial AMB; an axial AMB's two leave lanes
/// empty, which stay at zero flux and never switch).
const LANES: usize = 4;

/// The magnets of one bearing over a clocked half step, as lanes of equal-length arrays (which
/// the compiler turns into vector instructions): flux, held voltage level (-1, 0, +1), the flux
/// update of a whole tick, and the running integral of Psi^2 for the mean force.
#[derive(Clone, Copy, Debug, Default)]
struct ClockedBank {
    flux: [f64; LANES],
    level: [f64; LANES],
    last_error: [f64; LANES],
    command: [f64; LANES],
    rate: [f64; LANES],
    inverse_inductance: [f64; LANES],
    force_coefficient: [f64; LANES],
    tick_decay: [f64; LANES],
    tick_gain: [f64; LANES],
    /// Psi^2 at the latest event, and twice the integral of Psi^2 since the half step began.
    square: [f64; LANES],
    twice_integral: [f64; LANES],
    /// The voltage of the latest interval (V).
    voltage: [f64; LANES],
    u_max: f64,
    period: f64,
}

impl ClockedBank {
    #[inline(always)]
    fn load(amp: &Amplifier, coils: &[HeldCoil], s: &State, inp: &Inputs, magnets: Range<usize>, period: f64) -> ClockedBank {
        // Empty lanes: no flux, no voltage, any positive R / L (their updates stay finite).
        let mut bank = ClockedBank { u_max: amp.u_max, period, rate: [1.0; LANES], ..Default::default() };
        for (k, (c, m)) in coils.iter().zip(magnets).enumerate() {
            let update = c.update(period);
            bank.flux[k] = s.flux[m];
            bank.level[k] = s.level[m].sign();
            bank.last_error[k] = s.last_error[m];
            bank.command[k] = inp.current_command[m];
            bank.rate[k] = c.rate;
            bank.inverse_inductance[k] = c.inverse_inductance;
            bank.force_coefficient[k] = c.force_coefficient;
            bank.tick_decay[k] = update.decay;
            bank.tick_gain[k] = update.gain;
            bank.square[k] = s.flux[m] * s.flux[m];
        }
        bank
    }

    /// The voltages held over a whole clock tick.
    #[inline(always)]
    fn hold_whole_tick(&mut self) {
        let (decay, gain) = (self.tick_decay, self.tick_gain);
        self.hold_with(&decay, &gain, self.period);
    }

    /// The voltages held over dt (a part of a tick).
    #[inline(always)]
    fn hold(&mut self, dt: f64) {
        let mut decay = [0.0; LANES];
        let mut gain = [0.0; LANES];
        for k in 0..LANES {
            let update = FluxUpdate::of(self.rate[k], dt);
            (decay[k], gain[k]) = (update.decay, update.gain);
        }
        self.hold_with(&decay, &gain, dt);
    }

    /// Psi <- d Psi + g U (the current cannot reverse), and the trapezoid of Psi^2 over dt.
    #[inline(always)]
    fn hold_with(&mut self, decay: &[f64; LANES], gain: &[f64; LANES], dt: f64) {
        for k in 0..LANES {
            let u = self.level[k] * self.u_max;
            let flux = (self.flux[k] * decay[k] + u * gain[k]).max(0.0);
            let square = flux * flux;
            self.twice_integral[k] += (self.square[k] + square) * dt;
            self.square[k] = square;
            self.flux[k] = flux;
            self.voltage[k] = u;
        }
    }

    /// The switching law at a tick, on the current I = Psi / L and the command.
    #[inline(always)]
    fn switch(&mut self, amp: &Amplifier) {
        for k in 0..LANES {
            let e = amp.error(self.flux[k] * self.inverse_inductance[k], self.command[k]);
            self.level[k] = amp.switch_sign(self.level[k], e, self.last_error[k]);
            self.last_error[k] = e;
        }
    }

    /// Back into the state: flux, level, last error; each magnet's mean force and its voltage
    /// over the last interval.
    #[inline(always)]
    fn store(&self, s: &mut State, magnets: Range<usize>, duration: f64, w: &mut Work) {
        for (k, m) in magnets.enumerate() {
            s.flux[m] = self.flux[k];
            s.level[m] = Level::from_sign(self.level[k]);
            s.last_error[m] = self.last_error[k];
            w.mean_magnet_force[m] = self.force_coefficient[k] * 0.5 * self.twice_integral[k] / duration;
            w.voltage[m] = self.voltage[k];
        }
    }
}

/// The unsaturated averaged current loop over dt: Psi(t) = T + (Psi0 - T) e^(-w_bw t) relaxes to
/// the target T = L I_cc. The factors of its end value and of the exact mean of Psi^2 (the force):
/// mean Psi^2 = T^2 + 2 T D m1 + D^2 m2 with D = Psi0 - T, m1 = (1 - e^(-b dt)) / (b dt) and
/// m2 = (1 - e^(-2 b dt)) / (2 b dt). (A trapezoid would be far off: the loop settles within a
/// fraction of a step.)
#[derive(Clone, Copy, Debug)]
pub struct Relaxation {
    decay: f64,
    m1: f64,
    m2: f64,
}

/// The factors of the last (bandwidth, dt) asked for (the half steps repeat the same length).
#[derive(Clone, Copy, Debug)]
pub struct RelaxationCache {
    key: (f64, f64),
    factors: Relaxation,
}

impl Default for RelaxationCache {
    fn default() -> Self {
        RelaxationCache { key: (f64::NAN, f64::NAN), factors: Relaxation { decay: 1.0, m1: 1.0, m2: 1.0 } }
    }
}

impl RelaxationCache {
    fn of(&mut self, bandwidth: f64, dt: f64) -> Relaxation {
        if self.key != (bandwidth, dt) {
            self.factors = Relaxation::new(bandwidth, dt);
            self.key = (bandwidth, dt);
        }
        self.factors
    }
}

impl Relaxation {
    fn new(bandwidth: f64, dt: f64) -> Relaxation {
        let x = bandwidth * dt;
        let mean_of = |x: f64| if x == 0.0 { 1.0 } else { -(-x).exp_m1() / x };
        Relaxation { decay: (-x).exp(), m1: mean_of(x), m2: mean_of(2.0 * x) }
    }
}

/// Magnet m over dt with the averaged amplifier (or an ideal current source without one): the
/// unsaturated current loop relaxes the flux to L I_cc at the loop's bandwidth (mean force exact,
/// [`Relaxation`]); a saturated one applies +/-Umax (the flux then changes at the coil's slow
/// R / L: mean force trapezoidal).
fn advance_continuous(p: &Plant, s: &mut State, inp: &Inputs, m: usize, dt: f64, relaxation: &Relaxation, w: &mut Work) {
    let c = w.coil[m];
    let amp = p.magnet(m).1;
    let command = inp.current_command[m];
    let before = s.flux[m];
    let u = amplifier_voltage(p, s, inp, m, c.inductance);
    let limit = amp.map_or(f64::INFINITY, |a| a.u_max);
    w.voltage[m] = u;
    if u.abs() < limit {
        let target = c.inductance * command.max(0.0);
        let d = before - target;
        s.flux[m] = target + d * relaxation.decay;
        let mean_square = target * target + 2.0 * target * d * relaxation.m1 + d * d * relaxation.m2;
        w.mean_magnet_force[m] = c.force_coefficient * mean_square;
    } else {
        s.flux[m] = c.update(dt).apply(before, u);
        w.mean_magnet_force[m] = 0.5 * (c.force(before) + c.force(s.flux[m]));
    }
}

/// The command `delay_ticks` clock ticks ago (the ring buffer holds the last commands).
fn delayed_command(ring: &mut [f64], command: f64, tick: u64) -> f64 {
    if ring.is_empty() {
        return command;
    }
    let slot = (tick as usize) % ring.len();
    std::mem::replace(&mut ring[slot], command)
}

/// T1 dYs/dt + Ys = Y over dt for Y linear in time from its start to its end value (exact).
pub fn advance_sensors(p: &Plant, s: &mut State, dt: f64, w: &Work) {
    let n = 2 * p.radial.len();
    for c in 0..p.channel_count() {
        let lag = if c < n { p.sensors[c / 2].lag } else { p.axial[c - n].sensor_lag };
        let (y0, y1) = (w.sensor_start[c], w.sensor_end[c]);
        s.sensor[c] = if lag > 0.0 {
            // Ys(t) = Y(t) - T1 slope + (Ys(0) - Y(0) + T1 slope) exp(-t / T1).
            let slope = (y1 - y0) / dt;
            y1 - lag * slope + (s.sensor[c] - y0 + lag * slope) * decay(dt / lag)
        } else {
            y1
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relaxation_gives_the_exact_mean_square_of_the_flux() {
        // Psi(t) = T + D e^(-b t) over dt with b dt = 5 (a loop that settles within the interval),
        // against a fine midpoint quadrature of Psi^2.
        let (b, dt, target, d) = (1e5, 5e-5, 0.02, -0.015);
        let r = Relaxation::new(b, dt);
        let exact = target * target + 2.0 * target * d * r.m1 + d * d * r.m2;
        let n = 200_000;
        let quadrature = (0..n)
            .map(|i| {
                let t = (i as f64 + 0.5) * dt / n as f64;
                let psi = target + d * (-b * t).exp();
                psi * psi
            })
            .sum::<f64>()
            / n as f64;
        assert!((exact - quadrature).abs() < 1e-9 * exact, "{exact} vs {quadrature}");
        assert!((r.decay - (-5f64).exp()).abs() < 1e-16);
    }
}
