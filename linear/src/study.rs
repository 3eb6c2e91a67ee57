//! One speed of a machine's linear analysis: the closed-loop modes, the spectral radius, the
//! sensitivity of every controlled channel and the compliance at every magnet section.

use crate::machine::MachineModel;
use crate::describing::{DampingDerivatives, DampingPerturbation};
use crate::modes::{eigenvalues, modes_of, nearest_eigenvalue, sort_least_damped_first, ClosedLoopMode, Spectrum, Whirl};
use crate::parallel::map_in_parallel;
use crate::response::{compliance, sensitivities, Resolvent};
use crate::sampled::{PeriodMap, SampledLoop};
use faer::c64;

/// The rotating-frame frequency (rad/s) of a closed-loop mode at the spin speed `omega`: |w - omega|
/// for a forward whirl, w + omega for a backward one, w otherwise.
fn rotating_frequency(mode: &ClosedLoopMode, omega: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * mode.frequency_hz;
    match mode.whirl {
        Whirl::Forward => (w - omega).abs(),
        Whirl::Backward => w + omega,
        _ => w,
    }
}

/// Rotating-frame frequencies closer than this (relative) share one loop.
const SAME_FREQUENCY: f64 = 1e-9;

/// The describing function of the inner damping of basis mode k is taken at no lower a frequency
/// than this times omega_k (its viscous equivalent g_k / w grows without bound as w -> 0).
pub const LOWEST_FREQUENCY: f64 = 1e-3;

/// The frequency (rad/s) at which each basis mode's inner damping is linearised for a closed-loop
/// mode of rotating-frame frequency w: w, clamped at [`LOWEST_FREQUENCY`] times omega_k.
pub fn inner_damping_frequencies(model: &MachineModel, w: f64) -> Vec<f64> {
    model.plant.omega.iter().map(|&wk| w.max(LOWEST_FREQUENCY * wk)).collect()
}

/// How [`closed_loop_at`] gives each mode its own describing function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DescribingFunction {
    /// By perturbation of the basis loop's eigenvalues ([`crate::describing`]), each mode where
    /// that is not accurate as `Exact`.
    Perturbed,
    /// Each mode's eigenvalue from the loop with every basis mode linearised at its frequency,
    /// one loop per distinct frequency.
    Exact,
}

/// The loop, its period map and its modes at `rpm` with the machine's gains, each mode with the
/// inner damping's describing function at its own frequency: the friction law's viscous
/// equivalent goes as 1 / frequency, and while a closed-loop mode dominates the motion every modal
/// coordinate oscillates at that mode's rotating-frame frequency, so the eigenvalue of each
/// oscillating mode is the one of the loop with every basis mode linearised at that frequency
/// ([`rotating_frequency`] of the mode in the loop at the basis frequencies) that continues it:
/// the nearest to its first-order continuation lambda_j + y_j dM x_j (y_j, x_j its left and right
/// eigenvectors, dM the change of the period map), found by perturbation
/// ([`DescribingFunction::Perturbed`]). The whirl, the rotor shares and the returned loop and
/// period map are those of the loop at the basis frequencies.
pub fn closed_loop_at(model: &MachineModel, rpm: f64) -> (SampledLoop, PeriodMap, Vec<ClosedLoopMode>) {
    closed_loop_with(model, rpm, DescribingFunction::Perturbed)
}

/// [`closed_loop_at`] with the describing function found as `how` says.
pub fn closed_loop_with(model: &MachineModel, rpm: f64, how: DescribingFunction) -> (SampledLoop, PeriodMap, Vec<ClosedLoopMode>) {
    let omega = rpm * std::f64::consts::PI / 30.0;
    let lp = model.sampled_loop(omega);
    let map = lp.period_map(&lp.gains());
    if map.m.nrows() == 0 {
        return (lp, map, Vec::new());
    }
    let inner_damping = model.inner_damping_numerators().iter().any(|&g| g > 0.0);
    // The derivatives (two more loops) on a second thread while this one decomposes the map.
    let (spectrum, derivatives) = std::thread::scope(|scope| {
        let derivatives = (inner_damping && how == DescribingFunction::Perturbed).then(|| scope.spawn(|| DampingDerivatives::new(model, omega, &lp, &map)));
        let spectrum = Spectrum::of(&map.m);
        (spectrum, derivatives.map(|d| d.join().expect("the derivatives do not panic")))
    });
    let indexed = modes_of(&spectrum, lp.t2, lp.plant.layout.as_ref());
    let (index, mut modes): (Vec<usize>, Vec<ClosedLoopMode>) = indexed.into_iter().unzip();
    if inner_damping {
        let groups = frequency_groups(&modes, omega);
        let perturbation = derivatives.map(|d| DampingPerturbation::new(&d, &spectrum));
        let mut exact: Vec<&(f64, Vec<usize>)> = Vec::new();
        for group in &groups {
            let (w, members) = group;
            let moved = perturbation.as_ref().map(|p| p.moved(&spectrum, *w, &members.iter().map(|&j| index[j]).collect::<Vec<_>>()));
            match moved {
                Some(values) if values.iter().all(Option::is_some) => {
                    for (&j, value) in members.iter().zip(values) {
                        modes[j].set_eigenvalue(value.expect("all some"), lp.t2);
                    }
                }
                _ => exact.push(group),
            }
        }
        let whole = map_in_parallel(&exact, |(w, _)| {
            let own = model.sampled_loop_at(omega, Some(&inner_damping_frequencies(model, *w)));
            own.period_map(&own.gains()).m
        });
        // The first-order continuations: from the perturbation where there is one, else from the
        // whole loop's change and the left eigenvectors.
        let mut left = None;
        for ((w, members), m) in exact.iter().zip(whole) {
            let continuations: Vec<c64> = match &perturbation {
                Some(p) => members.iter().map(|&j| p.first_order(&spectrum, *w, index[j])).collect(),
                None => {
                    let left = left.get_or_insert_with(|| spectrum.left_vectors());
                    let difference = &m - &map.m;
                    members.iter().map(|&j| spectrum.first_order(left, &difference, index[j])).collect()
                }
            };
            // One member (a forward mode near its critical speed, typically): the eigenvalue
            // nearest to its continuation by inverse iteration; else, and for the reference
            // `Exact`, the whole spectrum.
            let nearest = (members.len() == 1 && how == DescribingFunction::Perturbed).then(|| nearest_eigenvalue(&m, continuations[0])).flatten();
            let values = nearest.map_or_else(|| eigenvalues(&m), |v| vec![if v.im < 0.0 { v.conj() } else { v }]);
            take_nearest(&mut modes, members, &continuations, &values, lp.t2);
        }
        sort_least_damped_first(&mut modes);
    }
    (lp, map, modes)
}

/// Moves each member mode to the eigenvalue of `values` (upper half plane) nearest to its
/// first-order continuation (`continuations`, by member), each eigenvalue taken once.
fn take_nearest(modes: &mut [ClosedLoopMode], members: &[usize], continuations: &[c64], values: &[c64], t2: f64) {
    let mut used = vec![false; values.len()];
    for (&j, &lambda) in members.iter().zip(continuations) {
        let nearest = (0..values.len()).filter(|&i| !used[i] && values[i].im >= 0.0).min_by(|&x, &y| (values[x] - lambda).norm().total_cmp(&(values[y] - lambda).norm()));
        if let Some(i) = nearest {
            used[i] = true;
            modes[j].set_eigenvalue(values[i], t2);
        }
    }
}

/// The damping ratio from which a mode is not an oscillation: 1 / sqrt(2), above which a forced
/// response has no resonance. The describing function (the friction law's loss per cycle of a
/// harmonic motion) applies to the modes below it; those above keep the basis linearisation.
pub const OSCILLATING: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// The oscillating modes (frequency > 0, damping ratio below [`OSCILLATING`]) grouped by their
/// rotating-frame frequency (rad/s, > 0).
fn frequency_groups(modes: &[ClosedLoopMode], omega: f64) -> Vec<(f64, Vec<usize>)> {
    let mut groups: Vec<(f64, Vec<usize>)> = Vec::new();
    for (j, m) in modes.iter().enumerate().filter(|(_, m)| m.frequency_hz > 0.0 && m.damping_ratio < OSCILLATING) {
        let w = rotating_frequency(m, omega);
        match groups.iter_mut().find(|(g, _)| (g - w).abs() <= SAME_FREQUENCY * w) {
            Some((_, members)) => members.push(j),
            None => groups.push((w, vec![j])),
        }
    }
    groups
}

/// ISO 14839-3 zone limits of the peak sensitivity: A/B 3 (9.5 dB), B/C 4 (12 dB), C/D 5 (14 dB).
pub const ZONE_LIMITS: [(f64, char); 3] = [(3.0, 'A'), (4.0, 'B'), (5.0, 'C')];

/// The ISO 14839-3 zone of a peak sensitivity |G_s|.
pub fn zone(peak: f64) -> char {
    ZONE_LIMITS.iter().find(|(limit, _)| peak < *limit).map_or('D', |(_, z)| *z)
}

/// The largest |G| over a response and its frequency.
pub fn peak(f: &[f64], g: &[c64]) -> (f64, f64) {
    f.iter().zip(g).map(|(f, g)| (g.norm(), *f)).fold((0.0, f64::NAN), |best, x| if x.0 > best.0 { x } else { best })
}

/// The results at one speed.
#[derive(Clone, Debug)]
pub struct SpeedStudy {
    pub rpm: f64,
    pub spectral_radius: f64,
    /// Least damped first.
    pub modes: Vec<ClosedLoopMode>,
    /// Per controlled channel: its name and G_s at `frequencies`.
    pub sensitivity: Vec<(String, Vec<c64>)>,
    /// Per radial axis: its name and Y / F (m/N) at `frequencies`.
    pub compliance: Vec<(String, Vec<c64>)>,
}

/// What to compute besides the modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Responses {
    pub sensitivity: bool,
    pub compliance: bool,
}

/// The study of `model` at `rpm` with its own gains; frequency responses at `frequencies` (Hz).
/// The modes come from [`closed_loop_at`]; the frequency responses from the loop with every
/// mode's inner damping linearised at its basis frequency (a forced response at w would need every
/// mode linearised at w, one loop per frequency).
pub fn study(model: &MachineModel, rpm: f64, frequencies: &[f64], responses: Responses) -> SpeedStudy {
    let (_, _, modes) = closed_loop_at(model, rpm);
    let spectral_radius = modes.first().map_or(0.0, |m| m.lambda.norm());
    let needs_loop = responses.sensitivity || responses.compliance;
    let lp = model.sampled_loop(rpm * std::f64::consts::PI / 30.0);
    let map = lp.period_map(&lp.gains());
    let resolvent = needs_loop.then(|| Resolvent::new(&map.m));
    let sensitivity = match (&resolvent, responses.sensitivity) {
        (Some(r), true) => lp.channels.iter().map(|ch| ch.name.clone()).zip(sensitivities(&lp, &map, r, frequencies)).collect(),
        _ => Vec::new(),
    };
    let compliance = match (&resolvent, responses.compliance) {
        (Some(r), true) => {
            let plant_resolvent = Resolvent::new(&lp.plant.a);
            model.axes.iter().enumerate().map(|(a, (name, _))| (name.clone(), compliance(&lp, &map, r, &plant_resolvent, a, frequencies))).collect()
        }
        _ => Vec::new(),
    };
    SpeedStudy { rpm, spectral_radius, modes, sensitivity, compliance }
}

/// The modes at every speed of `rpms` (a damped Campbell diagram), each speed as
/// [`closed_loop_at`], the speeds on the machine's cores.
pub fn campbell(model: &MachineModel, rpms: &[f64]) -> Vec<Vec<ClosedLoopMode>> {
    map_in_parallel(rpms, |&rpm| closed_loop_at(model, rpm).2)
}

/// [`study`] at every speed of `rpms`, the speeds on the machine's cores.
pub fn studies(model: &MachineModel, rpms: &[f64], frequencies: &[f64], responses: Responses) -> Vec<SpeedStudy> {
    map_in_parallel(rpms, |&rpm| study(model, rpm, frequencies, responses))
}
