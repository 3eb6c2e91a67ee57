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

use super::amplifier::Amplifier;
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
pub fn advance(p: &Plant, s: &mut State, inp: &Inputs, t0: f64, t1: f64, hold: Hold, w: &mut Work) {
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
                let relaxation = w.relaxation.of(p.settings.amplifier_bandwidth, t1 - t0);
                for m in magnets {
                    advance_continuous(p, s, inp, m, t1 - t0, &relaxation, w);
                }
            }
        }
    }
}

/// A coil with the rotor held at one position over a half step: its flux update and force, and
/// the force impulse accumulated so far.
#[derive(Clone, Copy, Debug, Default)]
pub struct HeldCoil {
    inductance: f64,
    /// R / L (1/s).
    rate: f64,
    /// F = k Psi^2: with I = Psi / L, F = C (Psi / (L (S0 - y)))^2.
    force_coefficient: f64,
    /// The flux update over one whole clock tick.
    whole_tick: FluxUpdate,
    /// The force at the latest event (N) and its integral since the half step began (N s).
    force: f64,
    impulse: f64,
}

impl HeldCoil {
    fn new(magnet: &super::magnet::Magnet, y: f64) -> HeldCoil {
        let inductance = magnet.inductance(y);
        HeldCoil {
            inductance,
            rate: magnet.resistance / inductance,
            force_coefficient: magnet.force(1.0 / inductance, y),
            ..Default::default()
        }
    }

    fn force(&self, flux: f64) -> f64 {
        self.force_coefficient * flux * flux
    }

    /// The exact flux update over dt under a held voltage.
    fn update(&self, dt: f64) -> FluxUpdate {
        let decay = decay(self.rate * dt);
        FluxUpdate { decay, gain: (1.0 - decay) / self.rate }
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
/// on the current then. The flux update over a whole tick is computed once per half step. Times
/// within 1e-6 periods count as equal (the master's time, a sum of step sizes, drifts from the
/// clock's grid by round-off): a tick that close to t1 falls on t1, with no sliver after it.
#[allow(clippy::too_many_arguments)]
fn advance_clocked(amp: &Amplifier, s: &mut State, inp: &Inputs, bearing: usize, magnets: Range<usize>, period: f64, t0: f64, t1: f64, w: &mut Work) {
    let coils = &mut w.coil[magnets.clone()];
    let flux = &mut s.flux[magnets.clone()];
    let level = &mut s.level[magnets.clone()];
    let voltage = &mut w.voltage[magnets.clone()];
    let last_error = &mut s.last_error[magnets.clone()];
    let delayed = &mut s.delayed[magnets.clone()];
    let commands = &inp.current_command[magnets.clone()];
    for (c, &psi) in coils.iter_mut().zip(flux.iter()) {
        c.whole_tick = c.update(period);
        c.force = c.force(psi);
    }
    let snap = 1e-6 * period;
    let mut ticks = s.ticks[bearing];
    let mut t = t0;
    loop {
        let due = (ticks + 1) as f64 * period;
        let next = if (due - t1).abs() <= snap { t1 } else { t1.min(due) }.max(t);
        if next > t {
            let dt = next - t;
            let whole = (dt - period).abs() <= snap;
            for (((c, psi), l), u) in coils.iter_mut().zip(flux.iter_mut()).zip(level.iter()).zip(voltage.iter_mut()) {
                let update = if whole { c.whole_tick } else { c.update(dt) };
                *u = amp.voltage(*l);
                *psi = update.apply(*psi, *u);
                let after = c.force(*psi);
                c.impulse += 0.5 * (c.force + after) * dt;
                c.force = after;
            }
        }
        t = next;
        if t >= due - snap {
            ticks += 1;
            let magnets = coils.iter().zip(flux.iter()).zip(level.iter_mut()).zip(last_error.iter_mut()).zip(delayed.iter_mut()).zip(commands);
            for (((((c, psi), l), last), ring), &command) in magnets {
                let e = amp.error(psi / c.inductance, delayed_command(ring, command, ticks));
                *l = amp.switch(*l, e, *last);
                *last = e;
            }
        }
        if next >= t1 {
            break;
        }
    }
    s.ticks[bearing] = ticks;
    for (c, mean) in coils.iter_mut().zip(&mut w.mean_magnet_force[magnets]) {
        *mean = std::mem::take(&mut c.impulse) / (t1 - t0);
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
