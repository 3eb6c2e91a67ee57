//! The modal model of a finely meshed rotor: it converges up to 1e5 elements, to the modes of a
//! coarser mesh, and its build time grows linearly with the element count (the banded assembly
//! and subspace iteration are O(n K^2); a shift tied to the mesh, or a quadratic assembly, made
//! 1e4 elements cost 36 times 1e3 and 1e5 elements fail to converge).

use std::time::Instant;

use machine::Machine;
use rotor_model::ModalModel;

/// The test-stand example with its mesh refined to about `elements` elements in all (beyond the
/// machine file's limits, which are checked elsewhere).
fn refined_test_stand(elements: u32) -> Machine {
    let mut machine = Machine::from_toml(include_str!("../../examples/test-stand.toml")).expect("the example is valid");
    let length = machine.length();
    for s in &mut machine.sections {
        s.elements = ((s.length / length * elements as f64).round() as u32).max(1);
    }
    machine
}

/// The natural frequencies of the refined test stand's eigenmodes (not the Ritz values of its
/// static modes) and the seconds its build took (the best of `runs`, against the shared
/// machine's scatter).
fn build(elements: u32, runs: usize) -> (Vec<f64>, f64) {
    let machine = refined_test_stand(elements);
    let mut best = f64::INFINITY;
    let mut omega = Vec::new();
    for _ in 0..runs {
        let start = Instant::now();
        let (_, basis, _) = ModalModel::build(&machine).expect("the modal model builds");
        best = best.min(start.elapsed().as_secs_f64());
        omega = basis.omega[..basis.eigenmodes].to_vec();
    }
    (omega, best)
}

#[test]
fn a_fine_mesh_converges_to_the_same_modes_in_linear_time() {
    let (medium, _) = build(1_000, 1);
    let (coarse, t_coarse) = build(10_000, 3);
    let (fine, t_fine) = build(100_000, 1);
    // The mesh has converged at 1e3 elements (order 2 to 4 with the element length): 1e3 and 1e4
    // elements agree to 2e-8 in the first mode, 2e-7 in the highest kept. Finer meshes lose to
    // round-off (the stiffness of an element of length l goes as 1 / l^3): 1e5 elements move the
    // frequencies by a few 1e-6.
    for (k, ((m, a), b)) in medium.iter().zip(&coarse).zip(&fine).enumerate() {
        assert!((m - a).abs() <= 1e-6 * a.max(1.0), "mode {k}: {m} rad/s at 1e3 elements, {a} at 1e4");
        assert!((a - b).abs() <= 2e-5 * a.max(1.0), "mode {k}: {a} rad/s at 1e4 elements, {b} at 1e5");
    }
    // Linear work gives a ratio of 10; allow 2.5 times that for the scatter of a shared machine.
    // A quadratic part would give 100.
    let ratio = t_fine / t_coarse;
    assert!(ratio < 25.0, "1e5 elements took {t_fine:.3} s, 1e4 {t_coarse:.3} s: {ratio:.1} times");
}
