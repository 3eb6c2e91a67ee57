//! Speed of the rotor model: FE assembly, eigen-solution and every modal matrix for 50- and
//! 500-element rotors, and a Campbell diagram of 100 speeds for K = 20.
//! Run with `cargo bench -p rotor-model`.

use criterion::{criterion_group, criterion_main, Criterion};
use machine::Machine;
use rotor_model::{campbell, ModalModel};
use std::hint::black_box;

/// The test-stand example with its mesh refined to `elements` elements in all.
fn refined_test_stand(elements: u32) -> Machine {
    let text = include_str!("../../examples/test-stand.toml");
    let mut machine = Machine::from_toml(text).unwrap();
    let length = machine.length();
    for s in &mut machine.sections {
        s.elements = ((s.length / length * elements as f64).round() as u32).max(1);
    }
    machine.modal.modes = 20;
    machine
}

fn modal_model(c: &mut Criterion) {
    for elements in [50, 500] {
        let machine = refined_test_stand(elements);
        c.bench_function(&format!("modal model, {elements} elements"), |b| {
            b.iter(|| ModalModel::build(black_box(&machine)).unwrap())
        });
    }
}

/// The build time's growth with the mesh, 1e3 to 1e5 elements: linear (the banded assembly and the
/// subspace iteration are O(n K^2)) gives 10 times per decade, a quadratic part 100.
fn modal_model_fine_meshes(c: &mut Criterion) {
    let mut group = c.benchmark_group("modal model, fine mesh");
    group.sample_size(10);
    for elements in [1_000, 10_000, 100_000] {
        let machine = refined_test_stand(elements);
        group.bench_function(format!("{elements} elements"), |b| b.iter(|| ModalModel::build(black_box(&machine)).unwrap()));
    }
    group.finish();
}

fn campbell_diagram(c: &mut Criterion) {
    let machine = refined_test_stand(50);
    let (_, _, model) = ModalModel::build(&machine).unwrap();
    let stiffness = model.conservative_stiffness();
    let speeds: Vec<f64> = (0..100).map(|i| i as f64 * 6.0).collect();
    c.bench_function("campbell, 100 speeds, K = 20 (+ static modes)", |b| {
        b.iter(|| campbell::campbell(model.modal_mass, &model.gyroscopic, &stiffness, black_box(&speeds)).unwrap())
    });
}

criterion_group!(benches, modal_model, modal_model_fine_meshes, campbell_diagram);
criterion_main!(benches);
