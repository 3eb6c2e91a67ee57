//! `fmu-export modes`: the modal report (a table of the kept modes) and the Campbell diagram of a
//! machine, printed and optionally written as CSV.

use machine::Machine;
use rotor_model::campbell::{campbell, critical_speeds, CampbellPoint, CriticalSpeed};
use rotor_model::report::{mode_shapes, mode_summaries, ModeSummary};
use rotor_model::ModalModel;
use std::fmt::Write as _;
use std::path::Path;

/// A speed range in rpm: `from:to:count`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedRange {
    pub from: f64,
    pub to: f64,
    pub count: usize,
}

impl std::str::FromStr for SpeedRange {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let parts: Vec<&str> = s.split(':').collect();
        let bad = || format!("--speeds `{s}`: expected <from>:<to>:<count> in rpm, e.g. 0:6000:61");
        let [from, to, count] = parts.as_slice() else { return Err(bad()) };
        let from: f64 = from.trim().parse().map_err(|_| bad())?;
        let to: f64 = to.trim().parse().map_err(|_| bad())?;
        let count: usize = count.trim().parse().map_err(|_| bad())?;
        if !(from >= 0.0 && to > from && from.is_finite() && to.is_finite()) || !(2..=100_000).contains(&count) {
            return Err(format!("--speeds `{s}`: need 0 <= from < to and 2 <= count <= 100000"));
        }
        Ok(SpeedRange { from, to, count })
    }
}

impl SpeedRange {
    /// Default: 0 to 1.5 times the rated speed, or to the highest kept frequency for a machine without one.
    pub fn default_for(machine: &Machine, model: &ModalModel) -> SpeedRange {
        let rated_rpm = machine.spin.rated_speed * 30.0 / std::f64::consts::PI;
        let top = if rated_rpm > 0.0 {
            1.5 * rated_rpm
        } else {
            model.omega.last().copied().unwrap_or(1000.0) * 30.0 / std::f64::consts::PI
        };
        SpeedRange { from: 0.0, to: top.max(1.0), count: 61 }
    }

    pub fn rpm(&self) -> Vec<f64> {
        (0..self.count).map(|i| self.from + (self.to - self.from) * i as f64 / (self.count - 1) as f64).collect()
    }
}

/// Runs the subcommand: prints the report, writes the CSV files when `out` is given.
pub fn run(machine_path: &Path, out: Option<&Path>, speeds: Option<SpeedRange>) -> Result<(), String> {
    let machine = Machine::load(machine_path).map_err(|e| e.to_string())?;
    let (fe, basis, model) = ModalModel::build(&machine).map_err(|e| e.to_string())?;
    let summaries = mode_summaries(&fe, &basis, machine.sections.len());
    let speeds = speeds.unwrap_or_else(|| SpeedRange::default_for(&machine, &model));
    let rad_per_s: Vec<f64> = speeds.rpm().iter().map(|r| r * std::f64::consts::PI / 30.0).collect();
    let diagram = campbell(model.modal_mass, &model.gyroscopic, &model.conservative_stiffness(), &rad_per_s)
        .map_err(|e| e.to_string())?;
    let critical = critical_speeds(&diagram);
    print!("{}", report(&machine, &fe, &summaries, &critical));
    if let Some(dir) = out {
        std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        let joint_names: Vec<&str> = fe.joints.iter().map(|j| j.name.as_str()).collect();
        write(dir, "modes.csv", &modes_csv(&summaries, &joint_names))?;
        write(dir, "mode_shapes.csv", &mode_shapes_csv(&mode_shapes(&fe, &basis)))?;
        write(dir, "campbell.csv", &campbell_csv(&diagram))?;
        write(dir, "critical_speeds.csv", &critical_csv(&critical))?;
        println!("wrote modes.csv, mode_shapes.csv, campbell.csv and critical_speeds.csv to {}", dir.display());
    }
    Ok(())
}

fn write(dir: &Path, name: &str, text: &str) -> Result<(), String> {
    let path = dir.join(name);
    std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn section_name(machine: &Machine, i: usize) -> String {
    machine.sections[i].name.clone().unwrap_or_else(|| format!("section[{i}]"))
}

fn report(machine: &Machine, fe: &rotor_model::FeModel, modes: &[ModeSummary], critical: &[CriticalSpeed]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "machine {}: {} sections, {} elements, {} dofs per plane, mass {:.3} kg, polar inertia {:.4e} kg m^2, length {:.4} m",
        machine.name,
        machine.sections.len(),
        fe.elements.len(),
        fe.dofs(),
        fe.total_mass,
        fe.polar_inertia,
        machine.length()
    );
    let _ = writeln!(
        s,
        "{:>4} {:>12} {:>13} {:>10} {:>8} {:>8} {:>8}  {}",
        "mode", "f (Hz)", "omega (rad/s)", "mass/m0", "shaft", "support", "joints", "kinetic energy mostly in"
    );
    for m in modes {
        let _ = writeln!(
            s,
            "{:>4} {:>12.4} {:>13.4} {:>10.8} {:>7.1}% {:>7.1}% {:>7.1}%  {} ({:.0}%){}",
            m.index,
            m.frequency_hz,
            m.omega,
            m.modal_mass_ratio,
            100.0 * m.strain_in_shaft,
            100.0 * m.strain_in_supports,
            100.0 * m.strain_in_joints,
            section_name(machine, m.kinetic_section),
            100.0 * m.kinetic_share,
            if m.static_mode { "  [static deformation mode]" } else { "" }
        );
    }
    if critical.is_empty() {
        let _ = writeln!(s, "no critical speed in the speed range");
    }
    for c in critical {
        let _ = writeln!(
            s,
            "critical speed {:>10.1} rpm ({:.3} Hz): {} whirl of mode {}",
            c.speed * 30.0 / std::f64::consts::PI,
            c.speed / (2.0 * std::f64::consts::PI),
            if c.forward { "forward" } else { "backward" },
            c.mode + 1
        );
    }
    s
}

/// One row per mode; the last columns are the strain-energy share of each elastic connection.
fn modes_csv(modes: &[ModeSummary], joint_names: &[&str]) -> String {
    let mut s = String::from("mode,frequency_hz,omega_rad_s,modal_mass_ratio,strain_shaft,strain_supports,strain_joints,static_mode");
    for name in joint_names {
        let _ = write!(s, ",strain_joint_{name}");
    }
    s.push('\n');
    for m in modes {
        let _ = write!(
            s,
            "{},{:.10e},{:.10e},{:.12},{:.6},{:.6},{:.6},{}",
            m.index, m.frequency_hz, m.omega, m.modal_mass_ratio, m.strain_in_shaft, m.strain_in_supports, m.strain_in_joints, m.static_mode
        );
        for share in &m.strain_in_each_joint {
            let _ = write!(s, ",{share:.6}");
        }
        s.push('\n');
    }
    s
}

/// One row per FE node: x, then the displacement and rotation of every mode shape.
fn mode_shapes_csv(shapes: &[(f64, Vec<[f64; 2]>)]) -> String {
    let modes = shapes.first().map_or(0, |(_, m)| m.len());
    let mut s = String::from("x_m");
    for k in 1..=modes {
        let _ = write!(s, ",mode_{k}_displacement,mode_{k}_rotation");
    }
    s.push('\n');
    for (x, values) in shapes {
        let _ = write!(s, "{x:.10e}");
        for [u, theta] in values {
            let _ = write!(s, ",{u:.10e},{theta:.10e}");
        }
        s.push('\n');
    }
    s
}

fn campbell_csv(diagram: &[CampbellPoint]) -> String {
    let mut s = String::from("speed_rpm,mode,whirl,frequency_hz\n");
    for p in diagram {
        let rpm = p.speed * 30.0 / std::f64::consts::PI;
        for (whirl, branch) in [("forward", &p.whirl.forward), ("backward", &p.whirl.backward)] {
            for (k, w) in branch.iter().enumerate() {
                let _ = writeln!(s, "{rpm:.6},{},{whirl},{:.10e}", k + 1, w / (2.0 * std::f64::consts::PI));
            }
        }
    }
    s
}

fn critical_csv(critical: &[CriticalSpeed]) -> String {
    let mut s = String::from("speed_rpm,frequency_hz,mode,whirl\n");
    for c in critical {
        let _ = writeln!(
            s,
            "{:.6},{:.10e},{},{}",
            c.speed * 30.0 / std::f64::consts::PI,
            c.speed / (2.0 * std::f64::consts::PI),
            c.mode + 1,
            if c.forward { "forward" } else { "backward" }
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_range_parses_and_rejects() {
        assert_eq!("0:6000:61".parse::<SpeedRange>().unwrap(), SpeedRange { from: 0.0, to: 6000.0, count: 61 });
        for bad in ["0:6000", "a:b:c", "100:50:10", "0:100:1", "-5:100:10"] {
            assert!(bad.parse::<SpeedRange>().is_err(), "{bad}");
        }
        let r = SpeedRange { from: 0.0, to: 100.0, count: 3 }.rpm();
        assert_eq!(r, vec![0.0, 50.0, 100.0]);
    }
}
