//! The modal model's build time against the element count: the test stand's mesh refined to
//! 1e3, 1e4 and 1e5 elements (K = 8 modes with static modes, as the example), timed for the
//! finite-element assembly, the eigen-solution and the whole build, with the first natural
//! frequency (which shows the round-off of very fine meshes).
//! Run with `cargo run --release -p rotor-model --example modal_scaling [elements ...]`.

use std::time::Instant;

use machine::Machine;
use rotor_model::fe::{FeModel, FeOptions};
use rotor_model::modal::ModalBasis;
use rotor_model::ModalModel;

/// The test-stand example with its mesh refined to about `elements` elements in all.
fn refined_test_stand(elements: u32) -> Machine {
    let mut machine = Machine::from_toml(include_str!("../../examples/test-stand.toml")).expect("the example is valid");
    let length = machine.length();
    for s in &mut machine.sections {
        s.elements = ((s.length / length * elements as f64).round() as u32).max(1);
    }
    machine
}

fn main() {
    let counts: Vec<u32> = std::env::args().skip(1).map(|a| a.parse().expect("an element count")).collect();
    let counts = if counts.is_empty() { vec![1_000, 10_000, 100_000] } else { counts };
    println!("elements      fe (s)   eigen (s)   build (s)   omega_1 (rad/s)");
    for n in counts {
        let machine = refined_test_stand(n);
        let start = Instant::now();
        let fe = FeModel::build(&machine, FeOptions::default()).expect("FE model");
        let fe_time = start.elapsed().as_secs_f64();
        let start = Instant::now();
        ModalBasis::build(&fe, machine.modal.modes, machine.modal.static_modes).expect("modal basis");
        let eigen = start.elapsed().as_secs_f64();
        let start = Instant::now();
        let (_, basis, _) = ModalModel::build(&machine).expect("modal model");
        let build = start.elapsed().as_secs_f64();
        let elements = machine.sections.iter().map(|s| s.elements).sum::<u32>();
        println!("{elements:8} {fe_time:11.3} {eigen:11.3} {build:11.3}   {:.9}", basis.omega[0]);
    }
}
