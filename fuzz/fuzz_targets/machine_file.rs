//! Machine files: arbitrary bytes, and the two example machines with bytes changed, through
//! the reading every tool does (`Machine::from_bytes`: UTF-8, TOML, the schema, validation),
//! then the modal model (`ModalModel::build`) and both FMUs' variable tables of every machine
//! that validates. A valid machine must either build or be refused with an error; nothing may
//! panic, and every number a built model reports must be finite.

#![no_main]

use arbitrary::{Arbitrary, Unstructured};
use libfuzzer_sys::fuzz_target;

const EXAMPLES: [&[u8]; 2] = [include_bytes!("../../examples/test-stand.toml"), include_bytes!("../../examples/rsm.toml")];

/// An edit of an example file: a byte range replaced by other bytes.
#[derive(Arbitrary, Debug)]
struct Splice {
    at: u16,
    remove: u8,
    insert: Vec<u8>,
}

fn edited(example: bool, splices: &[Splice]) -> Vec<u8> {
    let mut bytes = EXAMPLES[example as usize].to_vec();
    for s in splices {
        let at = s.at as usize % (bytes.len() + 1);
        let end = (at + s.remove as usize).min(bytes.len());
        bytes.splice(at..end, s.insert.iter().copied());
    }
    bytes
}

/// Builds everything a machine file feeds; the results must be errors or finite models.
fn build(bytes: &[u8]) {
    let Ok(machine) = machine::Machine::from_bytes(bytes) else { return };
    let _ = machine::Machine::from_bytes(bytes).expect("validation is deterministic");
    if machine.sections.iter().map(|s| s.elements as usize).sum::<usize>() > 400 {
        return; // a large mesh is valid but takes seconds, not a finding
    }
    if let Ok((_, _, model)) = rotor_model::ModalModel::build(&machine) {
        assert!(model.omega.iter().all(|w| w.is_finite()), "non-finite modal frequency");
        let _ = fmu_rotor::model_description(&machine, bytes);
    }
    if let Ok(cfg) = fmu_amb::from_machine::controller_config(&machine) {
        let _ = fmu_amb::fmu::AmbFmu::new(&cfg, fmu_amb::fmu::MODEL_IDENTIFIER, &fmu_amb::fmu::guid(bytes));
    }
}

// The first byte chooses: even, the rest is the machine file itself (so that a corpus file is a
// readable TOML after one byte); odd, the rest is a list of splices into an example.
fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else { return };
    if mode % 2 == 0 {
        build(rest);
    } else if let Ok(splices) = Vec::<Splice>::arbitrary_take_rest(Unstructured::new(rest)) {
        build(&edited(mode % 4 == 3, &splices));
    }
});
