//! A fixed-step co-simulation master on the `fmi` crate (rust-fmi), one of the three masters the
//! interoperability test compares (tests/python/test_interop.py). It follows the schedule of
//! docs/conformance.md, which is libcosim's fixed-step algorithm:
//!
//! 1. instantiate every FMU, fmi2SetupExperiment(t0 = 0, no stop time, no tolerance),
//!    fmi2EnterInitializationMode;
//! 2. as many initialization sweeps as there are FMUs: every FMU gets its pending values set (the
//!    parameters in the first sweep, the transferred inputs after it) and its Real outputs read;
//!    then every output is transferred to the input of the same name in the other FMUs;
//! 3. fmi2ExitInitializationMode, read the outputs, transfer;
//! 4. at every communication point t_k = (k step_ns) / 1e9 (integer nanoseconds to seconds, as
//!    libcosim converts), every FMU: set the pending inputs, fmi2DoStep(t_k, t_{k+1} - t_k), read
//!    the outputs; then record and transfer.
//!
//! Usage: `cosim_master <rotor.fmu> <amb.fmu> <step_ns> <steps> [name=value ...] [name@k=value ...]`;
//! a value `true`/`false` sets a Boolean, any other a Real, on every FMU that declares the name,
//! in the first initialization sweep; `name@k=value` sets a Real input at communication point
//! t_k instead (before the step from t_k, after the transferred inputs).
//! Prints a line of the recorded names (`<fmu stem>.<variable>`, every Real output of each FMU
//! in model-description order), then one line per step: the outputs at t_{k+1} in Rust's
//! shortest round-trip notation, so the reader recovers the exact doubles; and on stderr the
//! real-time factor of the stepping (setting the inputs, fmi2DoStep, reading the outputs).

use std::io::Write;
use std::path::Path;

use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::schema::{Causality, ScalarVariableElement};
use fmi::traits::FmiImport;
use integration_tests::Fmu;

/// A start value from the command line.
enum Value {
    Real(f64),
    Boolean(bool),
}

/// One FMU instance with its outputs as last read and the values to set before its next call.
struct Slave {
    inst: InstanceCS,
    output_vrs: Vec<u32>,
    outputs: Vec<f64>,
    pending_vrs: Vec<u32>,
    pending_values: Vec<f64>,
}

/// An output of one slave that feeds the input of the same name of another.
struct Link {
    from: usize,
    output_index: usize,
    to: usize,
    input_vr: u32,
}

fn parse_parameter(arg: &str) -> (String, Value) {
    let (name, value) = arg.split_once('=').unwrap_or_else(|| panic!("{arg}: expected name=value"));
    let value = match value {
        "true" => Value::Boolean(true),
        "false" => Value::Boolean(false),
        v => Value::Real(v.parse().unwrap_or_else(|_| panic!("{arg}: not a number"))),
    };
    (name.to_string(), value)
}

/// A Real input set at communication point `step`.
struct Scheduled {
    step: u64,
    name: String,
    value: f64,
}

fn parse_scheduled(arg: &str) -> Option<Scheduled> {
    let (name, rest) = arg.split_once('@')?;
    let (step, value) = rest.split_once('=').unwrap_or_else(|| panic!("{arg}: expected name@k=value"));
    Some(Scheduled {
        step: step.parse().unwrap_or_else(|_| panic!("{arg}: {step} is not a step index")),
        name: name.to_string(),
        value: value.parse().unwrap_or_else(|_| panic!("{arg}: {value} is not a number")),
    })
}

fn declares(fmu: &Fmu, name: &str) -> bool {
    fmu.import.model_description().model_variable_by_name(name).is_ok()
}

fn stem(fmu: &Fmu) -> String {
    fmu.path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
}

fn real_inputs(fmu: &Fmu) -> Vec<String> {
    fmu.reals(Causality::Input)
}

fn links(fmus: &[Fmu]) -> Vec<Link> {
    let mut out = Vec::new();
    for (from, src) in fmus.iter().enumerate() {
        for (output_index, name) in src.reals(Causality::Output).iter().enumerate() {
            for (to, dst) in fmus.iter().enumerate() {
                if to != from && real_inputs(dst).contains(name) {
                    out.push(Link { from, output_index, to, input_vr: dst.vr(name) });
                }
            }
        }
    }
    out
}

fn is_boolean(fmu: &Fmu, name: &str) -> bool {
    let var = fmu.import.model_description().model_variable_by_name(name).expect("declared");
    matches!(var.elem, ScalarVariableElement::Boolean(_))
}

impl Slave {
    fn instantiate(fmu: &Fmu) -> Slave {
        let mut inst = fmu.import.instantiate_cs(&stem(fmu), false, false).expect("fmi2Instantiate");
        inst.setup_experiment(None, 0.0, None).expect("fmi2SetupExperiment");
        inst.enter_initialization_mode().expect("fmi2EnterInitializationMode");
        let output_vrs: Vec<u32> = fmu.reals(Causality::Output).iter().map(|n| fmu.vr(n)).collect();
        let outputs = vec![0.0; output_vrs.len()];
        Slave { inst, output_vrs, outputs, pending_vrs: Vec::new(), pending_values: Vec::new() }
    }

    fn set_parameters(&mut self, fmu: &Fmu, parameters: &[(String, Value)]) {
        for (name, value) in parameters.iter().filter(|(n, _)| declares(fmu, n)) {
            match value {
                Value::Boolean(b) => {
                    assert!(is_boolean(fmu, name), "{name} is not a Boolean");
                    self.inst.set_boolean(&[fmu.vr(name)], &[*b as i32]).expect("fmi2SetBoolean");
                }
                Value::Real(x) => self.queue(fmu.vr(name), *x),
            }
        }
    }

    fn queue(&mut self, vr: u32, value: f64) {
        match self.pending_vrs.iter().position(|v| *v == vr) {
            Some(i) => self.pending_values[i] = value,
            None => {
                self.pending_vrs.push(vr);
                self.pending_values.push(value);
            }
        }
    }

    fn flush_inputs(&mut self) {
        if !self.pending_vrs.is_empty() {
            self.inst.set_real(&self.pending_vrs, &self.pending_values).expect("fmi2SetReal");
        }
        self.pending_vrs.clear();
        self.pending_values.clear();
    }

    fn read_outputs(&mut self) {
        self.inst.get_real(&self.output_vrs, &mut self.outputs).expect("fmi2GetReal");
    }
}

fn transfer(slaves: &mut [Slave], links: &[Link]) {
    for l in links {
        let value = slaves[l.from].outputs[l.output_index];
        slaves[l.to].queue(l.input_vr, value);
    }
}

fn initialize(fmus: &[Fmu], slaves: &mut [Slave], links: &[Link], parameters: &[(String, Value)]) {
    for sweep in 0..slaves.len() {
        for (fmu, s) in fmus.iter().zip(slaves.iter_mut()) {
            if sweep == 0 {
                s.set_parameters(fmu, parameters);
            }
            s.flush_inputs();
            s.read_outputs();
        }
        transfer(slaves, links);
    }
    for s in slaves.iter_mut() {
        s.inst.exit_initialization_mode().expect("fmi2ExitInitializationMode");
        s.read_outputs();
    }
    transfer(slaves, links);
}

/// The communication point k: integer nanoseconds converted to seconds as libcosim does.
fn communication_point(k: u64, step_ns: u64) -> f64 {
    (k * step_ns) as f64 / 1e9
}

fn step_all(slaves: &mut [Slave], t: f64, h: f64) {
    for s in slaves.iter_mut() {
        s.flush_inputs();
        s.inst.do_step(t, h, true).unwrap_or_else(|e| panic!("fmi2DoStep at t = {t}: {e:?}"));
        s.read_outputs();
    }
}

fn write_row(out: &mut impl Write, slaves: &[Slave]) {
    let row: Vec<String> = slaves.iter().flat_map(|s| s.outputs.iter().map(|v| format!("{v:?}"))).collect();
    writeln!(out, "{}", row.join(" ")).expect("write stdout");
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    assert!(args.len() >= 4, "usage: cosim_master <rotor.fmu> <amb.fmu> <step_ns> <steps> [name=value ...]");
    let fmus = [Fmu::load(Path::new(&args[0])), Fmu::load(Path::new(&args[1]))];
    let step_ns: u64 = args[2].parse().expect("step_ns");
    let steps: u64 = args[3].parse().expect("steps");
    let (scheduled, parameters): (Vec<_>, Vec<_>) = args[4..].iter().partition(|a| a.contains('@'));
    let parameters: Vec<(String, Value)> = parameters.iter().map(|a| parse_parameter(a)).collect();
    let scheduled: Vec<Scheduled> = scheduled.iter().filter_map(|a| parse_scheduled(a)).collect();
    for name in parameters.iter().map(|(n, _)| n).chain(scheduled.iter().map(|s| &s.name)) {
        assert!(fmus.iter().any(|f| declares(f, name)), "no FMU declares {name}");
    }
    let links = links(&fmus);
    let mut slaves: Vec<Slave> = fmus.iter().map(Slave::instantiate).collect();
    initialize(&fmus, &mut slaves, &links, &parameters);

    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let names: Vec<String> = fmus.iter().flat_map(|f| f.reals(Causality::Output).into_iter().map(move |n| format!("{}.{n}", stem(f)))).collect();
    writeln!(out, "{}", names.join(" ")).expect("write stdout");
    let mut stepping = std::time::Duration::ZERO;
    for k in 0..steps {
        for set in scheduled.iter().filter(|s| s.step == k) {
            for (fmu, slave) in fmus.iter().zip(slaves.iter_mut()).filter(|(f, _)| declares(f, &set.name)) {
                slave.queue(fmu.vr(&set.name), set.value);
            }
        }
        let (t, t_next) = (communication_point(k, step_ns), communication_point(k + 1, step_ns));
        let started = std::time::Instant::now();
        step_all(&mut slaves, t, t_next - t);
        stepping += started.elapsed();
        write_row(&mut out, &slaves);
        transfer(&mut slaves, &links);
    }
    let wall = stepping.as_secs_f64();
    let simulated = communication_point(steps, step_ns);
    for s in slaves.iter_mut() {
        s.inst.terminate().expect("fmi2Terminate");
    }
    eprintln!("cosim_master: {steps} steps, {simulated} s simulated in {wall:.4} s of stepping (inputs set, fmi2DoStep, outputs read): {:.1}x real time", simulated / wall);
}
