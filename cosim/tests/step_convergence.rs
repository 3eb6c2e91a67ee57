//! Convergence of the nonlinear plant with its internal step: the test stand levitated at its
//! rated 3600 rpm on its magnets (the force's nonlinearity in current and gap, the coils' flux,
//! PID control sampled at 10 kHz, retainers armed). The synchronous (1x) response at the upper AMB,
//! fitted by least squares over six whole revolutions of the steady state, is computed at the
//! default step and at half and a quarter of it: halving the step must change it by less than
//! 0.1% (the convergence criterion; it changes by about 1e-4, then 1e-5).
//!
//! The amplifiers are the averaged ones: with the switching amplifiers the current wanders inside
//! the dead-zone band (+/- dU / R_fb), a broadband force noise that gives the test stand about
//! 1 um RMS of displacement beside its 9 um of 1x; any perturbation (a different step among them)
//! reshuffles the switching sequence, and the 1x of a six-revolution window then scatters by a
//! few per cent. That is the physics of the amplifier, not the integrator's error, and it averages
//! out only over long windows.

use cosim::Coupled;
use rotor_model::response::harmonic;

const MACHINE: &str = include_str!("../../examples/test-stand.toml");
const H: f64 = 1e-4;

/// The 1x amplitude (m) of the upper AMB's y displacement over six revolutions of the steady
/// state (its mean removed, then fitted in the spin angle), and the fit's residual RMS (m).
fn synchronous_amplitude(max_step: f64) -> (f64, f64) {
    let mut c = Coupled::new(MACHINE).unwrap();
    c.rotor.set_flag("spin.prescribed", true).unwrap();
    c.rotor.set_flag("amplifier.averaged", true).unwrap();
    let omega = 3600.0 / 60.0 * std::f64::consts::TAU;
    c.rotor.set("spin.initial_speed", omega).unwrap();
    c.rotor.set("drive.speed", omega).unwrap();
    c.rotor.set("integrator.max_step", max_step).unwrap();
    c.initialize().unwrap();
    let revolution = 1.0 / 60.0;
    let settle = (0.3 / H).round() as usize;
    let window = (6.0 * revolution / H).round() as usize;
    for _ in 0..settle {
        c.step(H).unwrap();
    }
    let (mut phi, mut y) = (Vec::with_capacity(window), Vec::with_capacity(window));
    for _ in 0..window {
        c.step(H).unwrap();
        phi.push(c.rotor.get("spin.angle").unwrap());
        y.push(c.rotor.get("upper.y.displacement").unwrap());
    }
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    y.iter_mut().for_each(|v| *v -= mean);
    let (amplitude, phase) = harmonic(&phi, &y, 1.0);
    let residual = phi.iter().zip(&y).map(|(p, v)| (v - amplitude * (p + phase).cos()).powi(2)).sum::<f64>() / y.len() as f64;
    (amplitude, residual.sqrt())
}

#[test]
fn halving_the_internal_step_changes_the_1x_response_by_less_than_a_thousandth() {
    let default_step = fmu_rotor::variables::DEFAULT_MAX_STEP;
    let (coarse, noise) = synchronous_amplitude(default_step);
    let (half, _) = synchronous_amplitude(default_step / 2.0);
    let (quarter, _) = synchronous_amplitude(default_step / 4.0);
    let first = (coarse - half).abs() / half;
    let second = (half - quarter).abs() / quarter;
    println!("1x at the upper AMB: {coarse:.6e} / {half:.6e} / {quarter:.6e} m (noise {noise:.2e} m); changes {first:.2e}, {second:.2e}");
    assert!(coarse > 1e-6, "the imbalance response is there: {coarse:e} m");
    assert!(first < 1e-3, "halving the step changed the 1x amplitude by {first:.2e}");
    assert!(second < 1e-3, "halving it again changed it by {second:.2e}");
}
