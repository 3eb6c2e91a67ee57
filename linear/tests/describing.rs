//! The inner damping's describing function by perturbation of the basis loop
//! (`linear_analysis::describing`) against the loops with every basis mode linearised at each
//! mode's frequency, computed whole, at every closed-loop mode of both example machines: at
//! standstill (every mode double), at low speed (forward and backward whirls close), near a
//! critical speed of the RSM (a mode's rotating-frame frequency low, its describing function large)
//! and at speed.

mod common;

use common::{model, rsm, test_stand};
use faer::c64;
use linear_analysis::machine::Options;
use linear_analysis::modes::{closed_loop_modes, ClosedLoopMode};
use linear_analysis::study::{closed_loop_with, DescribingFunction};

/// The mode of `modes` whose eigenvalue is nearest to `lambda`.
fn nearest(modes: &[ClosedLoopMode], lambda: c64) -> &ClosedLoopMode {
    modes.iter().min_by(|a, b| (a.lambda - lambda).norm().total_cmp(&(b.lambda - lambda).norm())).expect("modes")
}

/// Every mode by perturbation lies within 5% of its describing function's shift of the whole
/// loop's eigenvalue (the series' neglected terms are below 5% of the last kept one, the
/// forward differences' error below 1e-4 of the derivative), plus the eigenvalues' round-off.
fn check(machine: &str, toml: &[u8], rpms: &[f64]) {
    let model = model(toml, &[], Options::default());
    let mut worst: f64 = 0.0;
    for &rpm in rpms {
        let (_, basis_map, perturbed) = closed_loop_with(&model, rpm, DescribingFunction::Perturbed);
        let (lp, _, exact) = closed_loop_with(&model, rpm, DescribingFunction::Exact);
        let basis = closed_loop_modes(&basis_map, lp.t2, None);
        assert_eq!(perturbed.len(), exact.len(), "{machine} at {rpm} rpm: as many modes");
        let mut taken = vec![false; perturbed.len()];
        for e in &exact {
            let (i, p) = perturbed
                .iter()
                .enumerate()
                .filter(|(i, _)| !taken[*i])
                .min_by(|(_, a), (_, b)| (a.lambda - e.lambda).norm().total_cmp(&(b.lambda - e.lambda).norm()))
                .expect("a mode left");
            taken[i] = true;
            let shift = (e.lambda - nearest(&basis, e.lambda).lambda).norm();
            let error = (p.lambda - e.lambda).norm();
            assert!(
                error <= 0.05 * shift + 1e-10,
                "{machine} at {rpm} rpm, {:.3} Hz (damping ratio {:.4}): lambda {} by perturbation, {} whole, a shift of {shift:.3e}",
                e.frequency_hz,
                e.damping_ratio,
                p.lambda,
                e.lambda
            );
            if shift > 1e-9 {
                worst = worst.max(error / shift);
            }
        }
    }
    println!("{machine}: the largest error is {worst:.2e} of the describing function's shift");
}

#[test]
fn the_perturbed_modes_of_the_test_stand_are_those_of_the_whole_loops() {
    check("test-stand", test_stand(), &[0.0, 60.0, 3600.0, 5940.0]);
}

#[test]
fn the_perturbed_modes_of_the_rsm_are_those_of_the_whole_loops() {
    check("rsm", rsm(), &[0.0, 60.0, 1620.0, 3600.0, 5940.0]);
}
