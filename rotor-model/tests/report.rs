//! The modal report of the RSM example (two elastic connections: the weak element and the
//! clutch): each mode's strain-energy shares add up, per connection and in all, and the tabulated
//! mode shapes are the basis itself, read at the magnet sections as the modal rows H.

use machine::Machine;
use rotor_model::report::{mode_shapes, mode_summaries};
use rotor_model::ModalModel;

fn rsm() -> Machine {
    Machine::from_toml(include_str!("../../examples/rsm.toml")).expect("the RSM example is valid")
}

#[test]
fn strain_shares_add_up_per_connection_and_in_all() {
    let machine = rsm();
    let (fe, basis, _) = ModalModel::build(&machine).unwrap();
    assert_eq!(fe.joints.len(), 2, "the RSM has the weak element and the clutch");
    for m in mode_summaries(&fe, &basis, machine.sections.len()) {
        let each: f64 = m.strain_in_each_joint.iter().sum();
        assert!((each - m.strain_in_joints).abs() < 1e-12, "mode {}: {each} vs {}", m.index, m.strain_in_joints);
        let total = m.strain_in_shaft + m.strain_in_supports + m.strain_in_joints;
        assert!((total - 1.0).abs() < 1e-9, "mode {}: shares sum to {total}", m.index);
    }
}

#[test]
fn mode_shapes_at_the_magnet_sections_are_the_modal_rows() {
    let machine = rsm();
    let (fe, basis, model) = ModalModel::build(&machine).unwrap();
    let shapes = mode_shapes(&fe, &basis);
    assert_eq!(shapes.len(), fe.nodes.len());
    for (node, row) in fe.amb_nodes.iter().zip(&model.amb_rows) {
        let (x, values) = &shapes[*node];
        assert_eq!(*x, fe.nodes[*node]);
        for (k, (value, h)) in values.iter().zip(row).enumerate() {
            assert!((value[0] - h).abs() <= 1e-12 * h.abs().max(1e-12), "mode {} at node {node}: {} vs {h}", k + 1, value[0]);
        }
    }
}
