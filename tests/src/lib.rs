//! Helpers for the integration tests: find (build and export if needed) the FMUs of the example
//! machines, and drive an FMI 2.0 Co-Simulation instance through the `fmi` crate (rust-fmi) the
//! way an independent master does.

pub mod load;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::schema::{Causality, ScalarVariableElement};
use fmi::traits::FmiImport;

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("workspace root").to_path_buf()
}

/// The two FMUs of one machine.
#[derive(Clone, Debug)]
pub struct MachineFmus {
    pub name: String,
    pub rotor: PathBuf,
    pub amb: PathBuf,
}

const PACKAGES: [&str; 3] = ["fmu-export", "fmu-amb-export", "fmu-rotor-export"];

/// Where the exporter and the FMU libraries are built: cargo's profile fmu (Cargo.toml), in the
/// default target/ (CARGO_TARGET_DIR unset), as the scripts build them.
fn built() -> PathBuf {
    root().join("target").join("fmu")
}

fn products() -> Vec<PathBuf> {
    let r = built();
    vec![r.join("fmu-export"), r.join("libfmu_amb_export.so"), r.join("libfmu_rotor_export.so")]
}

fn mtime(p: &Path) -> Option<std::time::SystemTime> {
    std::fs::metadata(p).and_then(|m| m.modified()).ok()
}

/// The newest modification time of the Rust sources and manifests the FMUs are built from (the
/// workspace without target/, tests/, fuzz/ and hidden folders).
fn newest_source(dir: &Path) -> Option<std::time::SystemTime> {
    let mut newest = None;
    for entry in std::fs::read_dir(dir).ok()?.flatten() {
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        let time = if path.is_dir() {
            if name.starts_with('.') || ["target", "tests", "fuzz", "out", "scripts"].contains(&name.as_str()) {
                continue;
            }
            newest_source(&path)
        } else if name.ends_with(".rs") || name == "Cargo.toml" || name == "Cargo.lock" {
            mtime(&path)
        } else {
            None
        };
        newest = newest.max(time);
    }
    newest
}

static EXPORTS: Mutex<Option<HashMap<String, MachineFmus>>> = Mutex::new(None);

fn machine_name(toml_path: &Path) -> String {
    let text = std::fs::read_to_string(toml_path).unwrap_or_else(|e| panic!("{}: {e}", toml_path.display()));
    text.lines()
        .find_map(|l| {
            let l = l.trim();
            let rest = l.strip_prefix("name")?.trim_start().strip_prefix('=')?;
            Some(rest.trim().trim_matches('"').to_string())
        })
        .unwrap_or_else(|| panic!("{}: no name", toml_path.display()))
}

/// The FMUs of `examples/<example>.toml`, in target/fmus/<name>/. The FMU libraries and the
/// exporter (profile fmu, which `cargo test` does not build) are built when missing or older than
/// a Rust source or manifest of the workspace (scripts/setup builds them too); the FMUs are
/// exported again when older than the exporter, the libraries or the machine file.
pub fn example_fmus(example: &str) -> MachineFmus {
    let mut guard = EXPORTS.lock().unwrap_or_else(|p| p.into_inner());
    let map = guard.get_or_insert_with(HashMap::new);
    if let Some(f) = map.get(example) {
        return f.clone();
    }
    let root = root();
    let oldest_product = products().iter().map(|p| mtime(p)).collect::<Option<Vec<_>>>().and_then(|v| v.into_iter().min());
    if oldest_product.is_none_or(|o| newest_source(&root).is_some_and(|n| n > o)) {
        let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
        cmd.current_dir(&root).env_remove("CARGO_TARGET_DIR").args(["build", "--profile", "fmu"]);
        for p in PACKAGES {
            cmd.args(["-p", p]);
        }
        let st = cmd.status().expect("run cargo build");
        assert!(st.success(), "cargo build --profile fmu of the FMU libraries failed");
    }
    let machine = root.join("examples").join(format!("{example}.toml"));
    let name = machine_name(&machine);
    let out = root.join("target").join("fmus").join(&name);
    let fmus = MachineFmus {
        name: name.clone(),
        rotor: out.join(format!("{name}-rotor.fmu")),
        amb: out.join(format!("{name}-amb.fmu")),
    };
    let newest_input = products().iter().chain(std::iter::once(&machine)).filter_map(|p| mtime(p)).max();
    let oldest_output = [&fmus.rotor, &fmus.amb].iter().map(|p| mtime(p)).collect::<Option<Vec<_>>>().and_then(|v| v.into_iter().min());
    let stale = match (oldest_output, newest_input) {
        (Some(o), Some(i)) => o < i,
        _ => true,
    };
    if stale {
        std::fs::create_dir_all(&out).unwrap();
        let o = Command::new(built().join("fmu-export"))
            .arg(&machine)
            .arg("--out")
            .arg(&out)
            .output()
            .expect("run fmu-export");
        assert!(
            o.status.success(),
            "fmu-export {} failed:\n{}{}",
            machine.display(),
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
    }
    assert!(fmus.rotor.is_file() && fmus.amb.is_file(), "fmu-export did not write {fmus:?}");
    map.insert(example.to_string(), fmus.clone());
    fmus
}

/// An unpacked FMU with its variables by name.
pub struct Fmu {
    pub import: Fmi2Import,
    pub path: PathBuf,
}

impl Fmu {
    pub fn load(path: &Path) -> Fmu {
        let import: Fmi2Import = fmi::import::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        Fmu { import, path: path.to_path_buf() }
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.import
            .model_description()
            .model_variable_by_name(name)
            .unwrap_or_else(|_| panic!("{}: no variable {name}", self.path.display()))
            .value_reference
    }

    /// Names of the Real variables of a causality, in the model description's order.
    pub fn reals(&self, causality: Causality) -> Vec<String> {
        self.import
            .model_description()
            .model_variables
            .variables
            .iter()
            .filter(|v| v.causality == causality && matches!(v.elem, ScalarVariableElement::Real(_)))
            .map(|v| v.name.clone())
            .collect()
    }

    /// The names of the variables ending in `suffix`, without it (`<b>` of every `<b>.linear`).
    pub fn prefixes(&self, suffix: &str) -> Vec<String> {
        let variables = &self.import.model_description().model_variables.variables;
        variables.iter().filter_map(|v| v.name.strip_suffix(suffix).map(str::to_string)).collect()
    }

    pub fn start_real(&self, name: &str) -> Option<f64> {
        match &self.import.model_description().model_variable_by_name(name).ok()?.elem {
            ScalarVariableElement::Real(r) => r.start,
            _ => None,
        }
    }

    pub fn step_size(&self) -> f64 {
        self.import
            .model_description()
            .default_experiment
            .as_ref()
            .and_then(|d| d.step_size)
            .expect("DefaultExperiment stepSize")
    }

    /// A Co-Simulation instance, set up at t = 0 and initialized, with `booleans` set before.
    pub fn start(&self, name: &str, booleans: &[(&str, bool)]) -> InstanceCS {
        let mut inst = self.import.instantiate_cs(name, false, false).expect("fmi2Instantiate");
        init(&mut inst, self, booleans);
        inst
    }
}

/// setup, set the Booleans, enter and exit initialization mode.
pub fn init(inst: &mut InstanceCS, fmu: &Fmu, booleans: &[(&str, bool)]) {
    inst.setup_experiment(None, 0.0, None).expect("fmi2SetupExperiment");
    for (n, b) in booleans {
        inst.set_boolean(&[fmu.vr(n)], &[*b as i32]).expect("fmi2SetBoolean");
    }
    inst.enter_initialization_mode().expect("fmi2EnterInitializationMode");
    inst.exit_initialization_mode().expect("fmi2ExitInitializationMode");
}

/// A scripted run: at step k (t = k h) the inputs `inputs(k)` are set, the outputs are read and
/// appended to the record, then the FMU steps to (k + 1) h.
pub struct Script<'a> {
    pub h: f64,
    pub input_vrs: Vec<u32>,
    pub output_vrs: Vec<u32>,
    pub inputs: &'a (dyn Fn(usize) -> Vec<f64> + Sync),
}

impl Script<'_> {
    /// Steps `from..to`; returns the outputs read at each step, flattened.
    pub fn run(&self, inst: &mut InstanceCS, from: usize, to: usize) -> Vec<f64> {
        let mut rec = Vec::with_capacity((to - from) * self.output_vrs.len());
        let mut out = vec![0.0; self.output_vrs.len()];
        for k in from..to {
            let u = (self.inputs)(k);
            if !u.is_empty() {
                inst.set_real(&self.input_vrs, &u).expect("fmi2SetReal");
            }
            inst.get_real(&self.output_vrs, &mut out).expect("fmi2GetReal");
            rec.extend_from_slice(&out);
            inst.do_step(k as f64 * self.h, self.h, true).unwrap_or_else(|e| panic!("fmi2DoStep at step {k}: {e:?}"));
        }
        rec
    }
}

/// Bitwise equality of two records (NaN-safe), with the first difference in the message.
pub fn assert_bits_eq(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths differ");
    if let Some(i) = a.iter().zip(b).position(|(x, y)| x.to_bits() != y.to_bits()) {
        panic!("{what}: first difference at {i}: {} vs {}", a[i], b[i]);
    }
}

/// The load readings of `load` from hand-made /proc texts.
#[cfg(test)]
mod load_tests {
    use crate::load::Load;

    fn self_stat(utime: u64, stime: u64) -> String {
        format!("4242 (fmu suite) R 1 4242 4242 0 -1 4194304 100 0 0 0 {utime} {stime} 0 0 20 0 1 0 100 1000 100")
    }

    const CPUS: &str = "cpu0 1 0 0 0 0 0 0 0 0 0\ncpu1 1 0 0 0 0 0 0 0 0 0\n";

    #[test]
    fn others_and_steal_from_two_readings() {
        // Over 200 ticks of 2 CPUs (1 s): 60 user, 10 nice, 20 system, 95 idle, 5 iowait, 10 steal.
        // Busy without steal 90, of which this process 50: the others 40 ticks = 0.4 of a core.
        let a = Load::parse(&format!("cpu  1000 100 500 8000 50 0 0 30 0 0\n{CPUS}"), &self_stat(300, 20));
        let b = Load::parse(&format!("cpu  1060 110 520 8095 55 0 0 40 0 0\n{CPUS}"), &self_stat(340, 30));
        assert_eq!(a.fields_to(&b, "1.25"), "others=0.40 steal=5.0 load1=1.25");
    }

    #[test]
    fn unreadable_proc_gives_nan() {
        let a = Load::parse("", "");
        assert_eq!(a.fields_to(&a, "nan"), "others=nan steal=nan load1=nan");
    }
}
