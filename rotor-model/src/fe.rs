//! The finite-element rotor of one bending plane, assembled from the machine file: Timoshenko
//! elements (the paper's (1)), lumped disks, rigid or elastic connections between sections, the
//! support springs c_n at the radial AMB sections, and the distributed loads of section II.A.
//! Degrees of freedom are `(u, theta)` per node: dof `2 i` is u of node i, dof `2 i + 1` is theta.
//! Nodes are numbered along the shaft line, so every matrix is banded ([`SymBand`], half bandwidth 3).

use crate::beam::{circle_section, cowper_shear_coefficient, BeamElement};
use crate::band::SymBand;
use machine::{ConnectionKind, Machine, Orientation, POSITION_TOLERANCE};

/// Which physics the beam elements include (all of it by default; switches exist for checks
/// against Euler-Bernoulli closed forms).
#[derive(Clone, Copy, Debug)]
pub struct FeOptions {
    pub shear: bool,
    pub rotary_inertia: bool,
}

impl Default for FeOptions {
    fn default() -> Self {
        FeOptions { shear: true, rotary_inertia: true }
    }
}

/// One element of the mesh, between nodes `left` and `left + 1` (or the next node of its section).
#[derive(Clone, Debug)]
pub struct MeshElement {
    pub beam: BeamElement,
    pub left: usize,
    pub right: usize,
    pub section: usize,
    /// Position of the element's ends (m).
    pub x0: f64,
    pub x1: f64,
}

/// An elastic connection between two nodes at the same position.
#[derive(Clone, Debug)]
pub struct ElasticJoint {
    pub name: String,
    pub left: usize,
    pub right: usize,
    pub translational_stiffness: f64,
    pub rotational_stiffness: f64,
}

/// A lumped disk at a node.
#[derive(Clone, Debug)]
pub struct LumpedDisk {
    pub node: usize,
    pub mass: f64,
    pub polar_inertia: f64,
    pub diametral_inertia: f64,
    /// Eccentricity components e1, e2 in the rotor frame (m).
    pub e1: f64,
    pub e2: f64,
}

/// The assembled finite-element model of one bending plane.
#[derive(Clone, Debug)]
pub struct FeModel {
    /// Node positions x (m).
    pub nodes: Vec<f64>,
    pub elements: Vec<MeshElement>,
    pub joints: Vec<ElasticJoint>,
    pub disks: Vec<LumpedDisk>,
    /// Node of each radial AMB, sensor and retainer (in machine-file order).
    pub amb_nodes: Vec<usize>,
    pub support_stiffness: Vec<f64>,
    pub sensor_nodes: Vec<usize>,
    pub retainer_nodes: Vec<usize>,
    /// Node of each external load point.
    pub load_nodes: Vec<usize>,
    /// Mass matrix M (translational and rotary inertia, disks).
    pub mass: SymBand,
    /// Stiffness of the shaft, the elastic connections and the passive `[[support]]` springs,
    /// without the AMB support springs c_n.
    pub stiffness: SymBand,
    /// The support springs c_n at the AMB sections.
    pub support: SymBand,
    /// The integral of rho I Theta Theta plus the disks' Ip / 2: the gyroscopic matrix P at FE level.
    pub gyroscopic: SymBand,
    /// Geometric stiffness of the axial static force Q0(x) (vertical rotor; zero otherwise).
    pub geometric: SymBand,
    /// Attraction (r_e) and circulation (r_v) force matrices.
    pub attraction: SymBand,
    pub circulation: SymBand,
    /// Imbalance nodal loads per unit omega^2: from m e1 and from m e2.
    pub imbalance: [Vec<f64>; 2],
    /// Weight as a lateral nodal load along y (horizontal rotor; zero for a vertical one).
    pub lateral_weight: Vec<f64>,
    /// M 1_u: the nodal inertia loads per unit lateral acceleration of the whole rotor (the
    /// consistent load of the distributed mass plus the disks' masses; rotary inertia adds nothing
    /// to a rigid translation).
    pub translational_mass: Vec<f64>,
    /// Total mass m0 (kg) and polar moment of inertia about the axis (kg m^2).
    pub total_mass: f64,
    pub polar_inertia: f64,
}

/// A machine that cannot be turned into a rotor model.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelError(pub String);

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ModelError {}

impl FeModel {
    pub fn dofs(&self) -> usize {
        2 * self.nodes.len()
    }

    /// The node at position x; at an elastic joint (two nodes at one x), the node that ends the earlier section.
    pub fn node_at(&self, x: f64) -> Option<usize> {
        self.nodes.iter().position(|&n| (n - x).abs() < 1e-9_f64.max(POSITION_TOLERANCE))
    }

    /// Builds the model of a validated machine.
    pub fn build(machine: &Machine, options: FeOptions) -> Result<FeModel, ModelError> {
        let (nodes, elements, joints) = mesh(machine, options)?;
        let mut model = FeModel {
            mass: SymBand::zeros(2 * nodes.len()),
            stiffness: SymBand::zeros(2 * nodes.len()),
            support: SymBand::zeros(2 * nodes.len()),
            gyroscopic: SymBand::zeros(2 * nodes.len()),
            geometric: SymBand::zeros(2 * nodes.len()),
            attraction: SymBand::zeros(2 * nodes.len()),
            circulation: SymBand::zeros(2 * nodes.len()),
            imbalance: [vec![0.0; 2 * nodes.len()], vec![0.0; 2 * nodes.len()]],
            lateral_weight: vec![0.0; 2 * nodes.len()],
            translational_mass: vec![0.0; 2 * nodes.len()],
            nodes,
            elements,
            joints,
            disks: Vec::new(),
            amb_nodes: Vec::new(),
            support_stiffness: Vec::new(),
            sensor_nodes: Vec::new(),
            retainer_nodes: Vec::new(),
            load_nodes: Vec::new(),
            total_mass: 0.0,
            polar_inertia: 0.0,
        };
        model.locate_features(machine)?;
        model.assemble_elements(machine);
        model.assemble_joints_and_disks();
        model.assemble_supports();
        model.assemble_translational_mass();
        model.assemble_gravity(machine);
        Ok(model)
    }

    fn locate(&self, what: String, x: f64) -> Result<usize, ModelError> {
        self.node_at(x).ok_or_else(|| ModelError(format!("{what} at x = {x} m has no mesh node")))
    }

    fn locate_features(&mut self, m: &Machine) -> Result<(), ModelError> {
        for (i, b) in m.radial_ambs.iter().enumerate() {
            let node = self.locate(format!("radial_amb[{i}]"), b.position)?;
            self.amb_nodes.push(node);
            self.support_stiffness.push(b.support_stiffness);
        }
        for (i, s) in m.sensors.iter().enumerate() {
            let node = self.locate(format!("sensor[{i}]"), s.position)?;
            self.sensor_nodes.push(node);
        }
        for (i, r) in m.retainers.iter().enumerate() {
            let node = self.locate(format!("retainer[{i}]"), r.position)?;
            self.retainer_nodes.push(node);
        }
        for (i, l) in m.loads.iter().enumerate() {
            let node = self.locate(format!("load[{i}]"), l.position)?;
            self.load_nodes.push(node);
        }
        for (i, s) in m.supports.iter().enumerate() {
            let node = self.locate(format!("support[{i}]"), s.position)?;
            self.stiffness.add(2 * node, 2 * node, s.stiffness);
        }
        for (i, d) in m.disks.iter().enumerate() {
            let node = self.locate(format!("disk[{i}]"), d.position)?;
            let (mass, polar_inertia, diametral_inertia) = match &d.geometry {
                Some(g) => {
                    let rho = m.materials[&g.material].density;
                    disk_from_geometry(rho, g.outer_diameter, g.inner_diameter, g.thickness)
                }
                None => (d.mass.unwrap_or(0.0), d.polar_inertia.unwrap_or(0.0), d.diametral_inertia.unwrap_or(0.0)),
            };
            let (sin, cos) = libm::sincos(d.eccentricity_phase);
            let (e1, e2) = (d.eccentricity * cos, d.eccentricity * sin);
            self.disks.push(LumpedDisk { node, mass, polar_inertia, diametral_inertia, e1, e2 });
        }
        Ok(())
    }

    fn assemble_elements(&mut self, m: &Machine) {
        for e in &self.elements {
            let dofs = [2 * e.left, 2 * e.left + 1, 2 * e.right, 2 * e.right + 1];
            self.mass.add_element(&dofs, &e.beam.mass());
            self.stiffness.add_element(&dofs, &e.beam.stiffness());
            self.gyroscopic.add_element(&dofs, &e.beam.rotary_inertia_matrix());
            let mass_per_length = e.beam.mass_per_length();
            self.total_mass += mass_per_length * e.beam.length;
            self.polar_inertia += 2.0 * e.beam.density * e.beam.second_moment * e.beam.length;
            let pattern = e.beam.translational_pattern();
            for seal in &m.seals {
                let overlap = overlap(e.x0, e.x1, seal.from, seal.to) / e.beam.length;
                if overlap > 0.0 {
                    self.attraction.add_element(&dofs, &scaled(&pattern, seal.r_e * e.beam.length * overlap));
                    self.circulation.add_element(&dofs, &scaled(&pattern, seal.r_v * e.beam.length * overlap));
                }
            }
            for imbalance in &m.imbalances {
                if overlap(e.x0, e.x1, imbalance.from, imbalance.to) > 0.0 {
                    for (load, ecc) in self.imbalance.iter_mut().zip([imbalance.e1, imbalance.e2]) {
                        add_load(load, &dofs, e.beam.uniform_load(mass_per_length * ecc));
                    }
                }
            }
        }
    }

    fn assemble_joints_and_disks(&mut self) {
        for j in &self.joints {
            for (offset, k) in [(0, j.translational_stiffness), (1, j.rotational_stiffness)] {
                let (a, b) = (2 * j.left + offset, 2 * j.right + offset);
                self.stiffness.add(a, a, k);
                self.stiffness.add(b, b, k);
                self.stiffness.add(b, a, -k);
            }
        }
        for d in &self.disks {
            let (u, t) = (2 * d.node, 2 * d.node + 1);
            self.mass.add(u, u, d.mass);
            self.mass.add(t, t, d.diametral_inertia);
            self.gyroscopic.add(t, t, d.polar_inertia / 2.0);
            self.imbalance[0][u] += d.mass * d.e1;
            self.imbalance[1][u] += d.mass * d.e2;
            self.total_mass += d.mass;
            self.polar_inertia += d.polar_inertia;
        }
    }

    fn assemble_supports(&mut self) {
        for (&node, &c) in self.amb_nodes.iter().zip(&self.support_stiffness) {
            self.support.add(2 * node, 2 * node, c);
        }
    }

    /// Vertical rotor (x up): each rotor of the shaft line hangs in its axial AMB, so below the AMB
    /// it is in tension Q0 = weight of the rotor below, above it in compression by the weight above.
    /// Horizontal rotor: the weight is a lateral load along -y.
    fn assemble_gravity(&mut self, m: &Machine) {
        let g = m.gravity;
        match m.orientation {
            Orientation::Vertical => {
                for sections in machine::rotors(m) {
                    let elements: Vec<&MeshElement> = self.elements.iter().filter(|e| sections.contains(&e.section)).collect();
                    let (Some(first), Some(last)) = (elements.first(), elements.last()) else {
                        continue;
                    };
                    let (x0, x1) = (first.x0, last.x1);
                    let tol = POSITION_TOLERANCE;
                    let Some(axial) = m.axial_ambs.iter().find(|a| a.position >= x0 - tol && a.position <= x1 + tol) else {
                        continue;
                    };
                    let disks = self.disks_on(first.left..=last.right);
                    let weight = g * (elements.iter().map(|e| e.beam.mass_per_length() * e.beam.length).sum::<f64>()
                        + disks.iter().map(|d| d.1).sum::<f64>());
                    let mut geometric = std::mem::replace(&mut self.geometric, SymBand::zeros(0));
                    // The mass below each element's middle, accumulated along the rotor (the
                    // elements ascend in x): the elements below it, its lower half, the disks below.
                    let (mut distributed, mut disk_mass, mut next_disk) = (0.0, 0.0, 0);
                    for e in elements {
                        let mid = 0.5 * (e.x0 + e.x1);
                        while disks.get(next_disk).is_some_and(|d| d.0 < mid) {
                            disk_mass += disks[next_disk].1;
                            next_disk += 1;
                        }
                        let mass_per_length = e.beam.mass_per_length();
                        let below = g * (distributed + mass_per_length * (mid - e.x0) + disk_mass);
                        let tension = if mid < axial.position { below } else { below - weight };
                        let dofs = [2 * e.left, 2 * e.left + 1, 2 * e.right, 2 * e.right + 1];
                        geometric.add_element(&dofs, &e.beam.geometric_stiffness(tension));
                        distributed += mass_per_length * e.beam.length;
                    }
                    self.geometric = geometric;
                }
            }
            Orientation::Horizontal => {
                self.lateral_weight = self.translational_mass.iter().map(|m| -g * m).collect();
            }
        }
    }

    fn assemble_translational_mass(&mut self) {
        for e in &self.elements {
            let dofs = [2 * e.left, 2 * e.left + 1, 2 * e.right, 2 * e.right + 1];
            add_load(&mut self.translational_mass, &dofs, e.beam.uniform_load(e.beam.mass_per_length()));
        }
        for d in &self.disks {
            self.translational_mass[2 * d.node] += d.mass;
        }
    }

    /// (position, mass) of the disks on the nodes `nodes` (one rotor of the shaft line), by
    /// ascending position.
    fn disks_on(&self, nodes: std::ops::RangeInclusive<usize>) -> Vec<(f64, f64)> {
        let mut disks: Vec<(f64, f64)> = self.disks.iter().filter(|d| nodes.contains(&d.node)).map(|d| (self.nodes[d.node], d.mass)).collect();
        disks.sort_by(|a, b| a.0.total_cmp(&b.0));
        disks
    }
}

/// Mass, polar and diametral inertia of a solid or hollow cylindrical disk.
pub fn disk_from_geometry(density: f64, outer_diameter: f64, inner_diameter: f64, thickness: f64) -> (f64, f64, f64) {
    let (area, _) = circle_section(outer_diameter, inner_diameter);
    let mass = density * area * thickness;
    let polar = mass * (outer_diameter.powi(2) + inner_diameter.powi(2)) / 8.0;
    let diametral = polar / 2.0 + mass * thickness * thickness / 12.0;
    (mass, polar, diametral)
}

type Mesh = (Vec<f64>, Vec<MeshElement>, Vec<ElasticJoint>);

fn mesh(m: &Machine, options: FeOptions) -> Result<Mesh, ModelError> {
    let meshes = machine::section_meshes(m);
    let mut nodes: Vec<f64> = Vec::new();
    let mut elements = Vec::new();
    let mut joints = Vec::new();
    for (i, (section, xs)) in m.sections.iter().zip(&meshes).enumerate() {
        let joint = if i == 0 { None } else { m.connection_after(i - 1) };
        let elastic = joint.filter(|c| c.kind == ConnectionKind::Elastic);
        let first = match (nodes.len(), elastic) {
            (0, _) => {
                nodes.push(xs[0]);
                0
            }
            (n, Some(c)) => {
                nodes.push(xs[0]);
                joints.push(ElasticJoint {
                    name: c.name.clone().unwrap_or_else(|| c.after.clone()),
                    left: n - 1,
                    right: n,
                    translational_stiffness: c.translational_stiffness.unwrap_or(0.0),
                    rotational_stiffness: c.rotational_stiffness.unwrap_or(0.0),
                });
                n
            }
            (n, None) => n - 1,
        };
        let material = m
            .materials
            .get(&section.material)
            .ok_or_else(|| ModelError(format!("section[{i}].material \"{}\" is not defined", section.material)))?;
        let (area, second_moment) = circle_section(section.outer_diameter, section.inner_diameter);
        let shear_coefficient = section.shear_coefficient.unwrap_or_else(|| {
            cowper_shear_coefficient(section.outer_diameter, section.inner_diameter, material.poisson_ratio)
        });
        let mut left = first;
        for pair in xs.windows(2) {
            nodes.push(pair[1]);
            let right = nodes.len() - 1;
            let beam = BeamElement {
                length: pair[1] - pair[0],
                youngs_modulus: material.youngs_modulus,
                shear_modulus: material.shear_modulus(),
                density: material.density,
                area,
                second_moment,
                shear_coefficient,
                added_mass_per_length: section.added_mass_per_length,
                shear: options.shear,
                rotary_inertia: options.rotary_inertia,
            };
            elements.push(MeshElement { beam, left, right, section: i, x0: pair[0], x1: pair[1] });
            left = right;
        }
    }
    Ok((nodes, elements, joints))
}

fn overlap(a0: f64, a1: f64, b0: f64, b1: f64) -> f64 {
    (a1.min(b1) - a0.max(b0)).max(0.0)
}

fn scaled(m: &[[f64; 4]; 4], s: f64) -> [[f64; 4]; 4] {
    m.map(|row| row.map(|v| v * s))
}

fn add_load(target: &mut [f64], dofs: &[usize; 4], load: [f64; 4]) {
    for (&d, v) in dofs.iter().zip(load) {
        target[d] += v;
    }
}
