//! The modal report: for each kept mode its frequency, the check of the normalisation (3), and where
//! its energy lies (strain energy in the shaft, the supports and the elastic connections; the
//! section holding the largest share of kinetic energy).

use crate::fe::FeModel;
use crate::modal::ModalBasis;

/// One row of the modal report.
#[derive(Clone, Debug)]
pub struct ModeSummary {
    pub index: usize,
    /// omega_k (rad/s) and f_k = omega_k / 2 pi (Hz).
    pub omega: f64,
    pub frequency_hz: f64,
    /// phi^T M phi / m0: 1 for a correctly normalised mode (3).
    pub modal_mass_ratio: f64,
    /// Shares of the strain energy (sum to 1 for an elastic mode; all zero for a rigid-body mode).
    pub strain_in_shaft: f64,
    pub strain_in_supports: f64,
    pub strain_in_joints: f64,
    /// The share of each elastic connection (in the order of `FeModel::joints`; they sum to
    /// `strain_in_joints`).
    pub strain_in_each_joint: Vec<f64>,
    /// Section with the largest kinetic energy, and its share.
    pub kinetic_section: usize,
    pub kinetic_share: f64,
    /// Whether this basis vector came from the static deformation modes (their Ritz frequencies lie
    /// above the kept eigenmodes, being M-orthogonal to them, so they sort last).
    pub static_mode: bool,
}

/// The mode shapes at the FE nodes: per node its position x (m) and, per basis vector, the
/// lateral displacement and rotation of the m0-normalised shape (m and rad per unit modal
/// coordinate).
pub fn mode_shapes(fe: &FeModel, basis: &ModalBasis) -> Vec<(f64, Vec<[f64; 2]>)> {
    fe.nodes
        .iter()
        .enumerate()
        .map(|(n, &x)| (x, (0..basis.len()).map(|k| [basis.shapes[(2 * n, k)], basis.shapes[(2 * n + 1, k)]]).collect()))
        .collect()
}

/// The report of every basis vector.
pub fn mode_summaries(fe: &FeModel, basis: &ModalBasis, sections: usize) -> Vec<ModeSummary> {
    (0..basis.len()).map(|k| summarise(fe, basis, sections, k)).collect()
}

fn summarise(fe: &FeModel, basis: &ModalBasis, sections: usize, k: usize) -> ModeSummary {
    let phi: Vec<f64> = basis.shapes.col(k).iter().copied().collect();
    let element_dofs = |left: usize, right: usize| [2 * left, 2 * left + 1, 2 * right, 2 * right + 1];
    let quadratic = |m: &[[f64; 4]; 4], d: &[usize; 4]| -> f64 {
        (0..4).map(|i| (0..4).map(|j| phi[d[i]] * m[i][j] * phi[d[j]]).sum::<f64>()).sum()
    };
    let mut kinetic = vec![0.0; sections];
    let mut shaft = 0.0;
    for e in &fe.elements {
        let d = element_dofs(e.left, e.right);
        shaft += 0.5 * quadratic(&e.beam.stiffness(), &d);
        kinetic[e.section] += 0.5 * quadratic(&e.beam.mass(), &d);
    }
    let supports: f64 = fe.amb_nodes.iter().zip(&fe.support_stiffness).map(|(&n, c)| 0.5 * c * phi[2 * n].powi(2)).sum();
    let each_joint: Vec<f64> = fe
        .joints
        .iter()
        .map(|j| {
            0.5 * j.translational_stiffness * (phi[2 * j.left] - phi[2 * j.right]).powi(2)
                + 0.5 * j.rotational_stiffness * (phi[2 * j.left + 1] - phi[2 * j.right + 1]).powi(2)
        })
        .collect();
    let joints: f64 = each_joint.iter().sum();
    let total_strain = shaft + supports + joints;
    let share = |v: f64| if total_strain > 1e-300 { (v / total_strain).max(0.0) } else { 0.0 };
    let total_kinetic: f64 = kinetic.iter().sum();
    let (kinetic_section, most) = kinetic
        .iter()
        .enumerate()
        .fold((0, f64::MIN), |best, (i, &v)| if v > best.1 { (i, v) } else { best });
    let modal_mass = fe.mass.inner(&phi, &phi);
    ModeSummary {
        index: k + 1,
        omega: basis.omega[k],
        frequency_hz: basis.omega[k] / (2.0 * std::f64::consts::PI),
        modal_mass_ratio: modal_mass / basis.modal_mass,
        strain_in_shaft: share(shaft),
        strain_in_supports: share(supports),
        strain_in_joints: share(joints),
        strain_in_each_joint: each_joint.iter().map(|&e| share(e)).collect(),
        kinetic_section,
        kinetic_share: if total_kinetic > 0.0 { most / total_kinetic } else { 0.0 },
        static_mode: k >= basis.eigenmodes,
    }
}
