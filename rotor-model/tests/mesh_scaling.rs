//! The modal model of a finely meshed rotor: it converges up to 1e5 elements, to the modes of a
//! coarser mesh (a shift tied to the mesh made 1e5 elements fail to converge). That its build time
//! grows linearly with the element count (the banded assembly and subspace iteration are
//! O(n K^2)) is the benchmark's to show: `cargo bench -p rotor-model --bench modal` times 1e3,
//! 1e4 and 1e5 elements.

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
/// static modes).
fn build(elements: u32) -> Vec<f64> {
    let (_, basis, _) = ModalModel::build(&refined_test_stand(elements)).expect("the modal model builds");
    basis.omega[..basis.eigenmodes].to_vec()
}

#[test]
fn a_fine_mesh_converges_to_the_same_modes() {
    let medium = build(1_000);
    let coarse = build(10_000);
    let fine = build(100_000);
    // The mesh has converged at 1e3 elements (order 2 to 4 with the element length): 1e3 and 1e4
    // elements agree to 2e-8 in the first mode, 2e-7 in the highest kept. Finer meshes lose to
    // round-off (the stiffness of an element of length l goes as 1 / l^3): 1e5 elements move the
    // frequencies by a few 1e-6.
    for (k, ((m, a), b)) in medium.iter().zip(&coarse).zip(&fine).enumerate() {
        assert!((m - a).abs() <= 1e-6 * a.max(1.0), "mode {k}: {m} rad/s at 1e3 elements, {a} at 1e4");
        assert!((a - b).abs() <= 2e-5 * a.max(1.0), "mode {k}: {a} rad/s at 1e4 elements, {b} at 1e5");
    }
}
