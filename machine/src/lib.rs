//! The machine file: one TOML file describes a flexible rotor on active magnetic bearings, from which
//! the exporter builds both FMUs. [`Machine::from_toml`] parses and validates it; every mistake is
//! reported with the field, the value and the allowed range.

mod schema;
pub mod units;
mod validate;

pub use schema::*;
pub use validate::{MAX_ELEMENTS, MAX_NAME_LENGTH, POSITION_TOLERANCE, SAMPLING_PERIOD_RANGE};

/// The machine file's name in an FMU's resources/ folder, where both FMUs read it at instantiation.
pub const RESOURCE_FILE: &str = "machine.toml";

use std::fmt;
use std::path::Path;

/// A machine file that could not be read, parsed or validated.
#[derive(Clone, Debug, PartialEq)]
pub enum MachineError {
    Io { path: String, message: String },
    /// TOML syntax, an unknown key, a missing field, a wrong type or unit (with line and column).
    Parse(String),
    /// A value outside its allowed range.
    Invalid { field: String, value: String, allowed: String },
    /// Several problems at once.
    Many(Vec<MachineError>),
}

impl fmt::Display for MachineError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            MachineError::Io { path, message } => write!(f, "cannot read machine file {path}: {message}"),
            MachineError::Parse(message) => write!(f, "machine file: {}", message.trim_end()),
            MachineError::Invalid { field, value, allowed } => {
                write!(f, "machine file: `{field}` = {value}: allowed is {allowed}")
            }
            MachineError::Many(errors) => {
                for (i, e) in errors.iter().enumerate() {
                    if i > 0 {
                        writeln!(f)?;
                    }
                    write!(f, "{e}")?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for MachineError {}

impl Machine {
    /// Parses and validates a machine file's text.
    pub fn from_toml(text: &str) -> Result<Machine, MachineError> {
        let machine: Machine = toml::from_str(text).map_err(|e| MachineError::Parse(e.to_string()))?;
        match validate::validate(&machine) {
            Ok(()) => Ok(machine),
            Err(mut errors) if errors.len() == 1 => Err(errors.remove(0)),
            Err(errors) => Err(MachineError::Many(errors)),
        }
    }

    /// Reads, parses and validates a machine file.
    pub fn load(path: &Path) -> Result<Machine, MachineError> {
        Machine::read(path).map(|(_, machine)| machine)
    }

    /// Reads, parses and validates a machine file; also returns its bytes (the FMUs' GUID is a
    /// hash of them).
    pub fn read(path: &Path) -> Result<(Vec<u8>, Machine), MachineError> {
        let bytes = std::fs::read(path).map_err(|e| MachineError::Io { path: path.display().to_string(), message: e.to_string() })?;
        let machine = Machine::from_bytes(&bytes)?;
        Ok((bytes, machine))
    }

    /// Parses and validates a machine file's bytes (UTF-8 TOML).
    pub fn from_bytes(bytes: &[u8]) -> Result<Machine, MachineError> {
        let text = std::str::from_utf8(bytes).map_err(|e| MachineError::Parse(format!("not UTF-8 text: {e}")))?;
        Machine::from_toml(text)
    }

    /// Total length of the rotor (m).
    pub fn length(&self) -> f64 {
        self.sections.iter().map(|s| s.length).sum()
    }

    /// Start position x of every section (m).
    pub fn section_starts(&self) -> Vec<f64> {
        self.sections
            .iter()
            .scan(0.0, |x, s| {
                let start = *x;
                *x += s.length;
                Some(start)
            })
            .collect()
    }

    /// The connection that joins section `i` to section `i + 1`, if it is not the default rigid one.
    pub fn connection_after(&self, i: usize) -> Option<&Connection> {
        let name = self.sections[i].name.as_deref()?;
        self.connections.iter().find(|c| c.after == name)
    }

    /// Mass (kg) of the sections in `sections` and of the disks on them: a uniform section of
    /// outer and inner diameter D, d and length l weighs rho pi (D^2 - d^2) l / 4 plus its added mass.
    pub fn rotor_mass(&self, sections: std::ops::Range<usize>) -> f64 {
        let starts = self.section_starts();
        let x0 = starts[sections.start];
        let x1 = starts[sections.end - 1] + self.sections[sections.end - 1].length;
        let shaft: f64 = self.sections[sections]
            .iter()
            .map(|s| {
                let area = std::f64::consts::PI / 4.0 * (s.outer_diameter.powi(2) - s.inner_diameter.powi(2));
                (self.materials[&s.material].density * area + s.added_mass_per_length) * s.length
            })
            .sum();
        let disks: f64 = self
            .disks
            .iter()
            .filter(|d| d.position >= x0 - POSITION_TOLERANCE && d.position <= x1 + POSITION_TOLERANCE)
            .map(|d| match &d.geometry {
                Some(g) => {
                    let area = std::f64::consts::PI / 4.0 * (g.outer_diameter.powi(2) - g.inner_diameter.powi(2));
                    self.materials[&g.material].density * area * g.thickness
                }
                None => d.mass.unwrap_or(0.0),
            })
            .sum();
        shaft + disks
    }

    /// The rotor (range of sections) that holds position x.
    pub fn rotor_at(&self, x: f64) -> std::ops::Range<usize> {
        let starts = self.section_starts();
        rotors(self)
            .into_iter()
            .find(|r| x <= starts[r.end - 1] + self.sections[r.end - 1].length + POSITION_TOLERANCE)
            .unwrap_or(0..self.sections.len())
    }

    /// The log decrement delta of mode `k` (0 when none is given).
    pub fn log_decrement(&self, k: usize) -> f64 {
        match self.inner_damping.log_decrement.as_slice() {
            [] => 0.0,
            [one] => *one,
            all => all.get(k).copied().unwrap_or(0.0),
        }
    }
}

/// The rotors of the shaft line: ranges of section indices separated by connections that do not
/// transmit axial force. Each rotor hangs in (at most) one axial AMB.
pub fn rotors(m: &Machine) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = 0;
    for i in 0..m.sections.len() {
        let split = i + 1 == m.sections.len() || m.connection_after(i).is_some_and(|c| !c.transmits_axial_force);
        if split {
            out.push(start..i + 1);
            start = i + 1;
        }
    }
    out
}

/// Positions where the finite-element mesh needs a node: every feature of the machine.
pub fn feature_positions(m: &Machine) -> Vec<f64> {
    let mut x: Vec<f64> = Vec::new();
    x.extend(m.disks.iter().map(|d| d.position));
    x.extend(m.radial_ambs.iter().map(|b| b.position));
    x.extend(m.sensors.iter().map(|s| s.position));
    x.extend(m.supports.iter().map(|s| s.position));
    x.extend(m.loads.iter().map(|l| l.position));
    x.extend(m.retainers.iter().map(|r| r.position));
    x.extend(m.axial_ambs.iter().map(|a| a.position));
    x.extend(m.imbalances.iter().flat_map(|e| [e.from, e.to]));
    x.extend(m.seals.iter().flat_map(|s| [s.from, s.to]));
    x
}

/// The finite-element mesh along x: element boundaries of every section (each split into its
/// `elements` equal parts), with nodes added at every feature position, and the section index of
/// each element. Returned as `(nodes per section)`: the node positions of each section, first and last included.
pub fn section_meshes(m: &Machine) -> Vec<Vec<f64>> {
    let features = feature_positions(m);
    let starts = m.section_starts();
    m.sections
        .iter()
        .zip(starts)
        .map(|(s, x0)| {
            let x1 = x0 + s.length;
            let mut nodes: Vec<f64> = (0..=s.elements).map(|k| x0 + s.length * k as f64 / s.elements as f64).collect();
            nodes.extend(features.iter().copied().filter(|&x| x > x0 && x < x1));
            nodes.sort_by(f64::total_cmp);
            nodes.dedup_by(|a, b| (*a - *b).abs() < POSITION_TOLERANCE.max(1e-9 * s.length));
            nodes
        })
        .collect()
}

/// Degrees of freedom per bending plane of the finite-element model: (u, theta) at every node; an
/// elastic connection keeps two nodes at the joint, a rigid one merges them.
pub fn finite_element_dofs(m: &Machine) -> usize {
    if m.sections.iter().any(|s| !(s.length > 0.0) || s.elements == 0 || s.elements > 1000) {
        return 0;
    }
    let meshes = section_meshes(m);
    let mut nodes = meshes.iter().map(|n| n.len()).sum::<usize>();
    for i in 0..m.sections.len().saturating_sub(1) {
        if m.connection_after(i).is_none_or(|c| c.kind == ConnectionKind::Rigid) {
            nodes -= 1;
        }
    }
    2 * nodes
}
