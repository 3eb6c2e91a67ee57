//! Inner damping of the rotor material and joints, the paper's (5)-(10): for each mode, in the
//! frame turning with the rotor (8), A = a cos(phi) + b sin(phi), B = -a sin(phi) + b cos(phi),
//! the friction force R_i = -r_i chi |q_i|^alpha sign(dq_i/dt) with the partial rigidity
//! r_i = m0 omega_i^2 (5); chi follows from the log decrement delta_i through psi = 2 delta and (6),
//! chi = delta (alpha + 1) / (4 Delta_ref^(alpha - 1)) (for alpha = 1, chi = delta / 2 as in (7));
//! the forces return to the fixed frame by (10).
//!
//! Regularisation: sign(v) is replaced by v / sqrt(v^2 + eps^2) with eps = 1e-2 times the speed
//! amplitude omega_i sqrt(q^2 + (v / omega_i)^2) of the mode's current oscillation. The force then
//! differs from the ideal one only within a velocity window of relative width 1e-2 around the
//! turning points, where q moves by a relative 1e-4: the energy lost per cycle changes by ~1e-4.

/// Relative width of the regularisation window.
pub const SIGN_REGULARISATION: f64 = 1e-2;

/// Per mode r_i chi_i, and the exponent alpha.
#[derive(Clone, Debug, PartialEq)]
pub struct InnerDamping {
    pub coefficient: Vec<f64>,
    pub alpha: f64,
}

impl InnerDamping {
    /// The damping of a machine's modes; None when every log decrement is zero.
    pub fn new(machine: &machine::Machine, modal_mass: f64, omega: &[f64]) -> Option<InnerDamping> {
        let d = &machine.inner_damping;
        let alpha = d.alpha;
        let coefficient: Vec<f64> = omega
            .iter()
            .enumerate()
            .map(|(k, w)| {
                let chi = machine.log_decrement(k) * (alpha + 1.0) / (4.0 * libm::pow(d.reference_amplitude, alpha - 1.0));
                modal_mass * w * w * chi
            })
            .collect();
        coefficient.iter().any(|&c| c != 0.0).then_some(InnerDamping { coefficient, alpha })
    }

    /// Adds the generalized forces (10) of the inner damping to `ga`, `gb`; `angle` is
    /// (sin phi, cos phi) of the rotation angle.
    #[allow(clippy::too_many_arguments)]
    pub fn add_forces(&self, omega_k: &[f64], a: &[f64], b: &[f64], va: &[f64], vb: &[f64], angle: (f64, f64), speed: f64, ga: &mut [f64], gb: &mut [f64]) {
        if self.alpha == 1.0 {
            add_forces_linear_in_amplitude(&self.coefficient, omega_k, a, b, va, vb, angle, speed, ga, gb);
        } else {
            let alpha = self.alpha;
            add_forces_of(&self.coefficient, |q: f64| libm::pow(q.abs(), alpha), omega_k, a, b, va, vb, angle, speed, ga, gb);
        }
    }
}

/// [`InnerDamping::add_forces`] for alpha = 1 (the paper's linear law in the amplitude, |q|): in
/// vector lanes, without branches (compiled also for AVX2, chosen at run time, with the same
/// arithmetic).
#[allow(clippy::too_many_arguments)]
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn add_forces_linear_in_amplitude(coefficient: &[f64], omega_k: &[f64], a: &[f64], b: &[f64], va: &[f64], vb: &[f64], angle: (f64, f64), speed: f64, ga: &mut [f64], gb: &mut [f64]) {
    add_forces_of(coefficient, f64::abs, omega_k, a, b, va, vb, angle, speed, ga, gb);
}

/// The forces (10) of the friction R_i = -r_i chi |q_i|^alpha sign(dq_i/dt), with r_i chi of each
/// mode in `coefficient` and |q|^alpha given as `amplitude`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn add_forces_of(coefficient: &[f64], amplitude: impl Fn(f64) -> f64, omega_k: &[f64], a: &[f64], b: &[f64], va: &[f64], vb: &[f64], angle: (f64, f64), speed: f64, ga: &mut [f64], gb: &mut [f64]) {
    let (sin, cos) = angle;
    let n = coefficient.len();
    let (a, b, va, vb, omega_k, ga, gb) = (&a[..n], &b[..n], &va[..n], &vb[..n], &omega_k[..n], &mut ga[..n], &mut gb[..n]);
    for k in 0..n {
        let c = coefficient[k];
        let rot_a = a[k] * cos + b[k] * sin;
        let rot_b = -a[k] * sin + b[k] * cos;
        let rate_a = va[k] * cos + vb[k] * sin + speed * rot_b;
        let rate_b = -va[k] * sin + vb[k] * cos - speed * rot_a;
        let f_a = -c * amplitude(rot_a) * smooth_sign(rate_a, rot_a, omega_k[k]);
        let f_b = -c * amplitude(rot_b) * smooth_sign(rate_b, rot_b, omega_k[k]);
        ga[k] += f_a * cos - f_b * sin;
        gb[k] += f_a * sin + f_b * cos;
    }
}

/// sign(v) regularised over a window proportional to the oscillation's speed amplitude:
/// v / sqrt(v^2 + eps^2) with eps^2 = eta^2 (omega^2 q^2 + v^2), in one square root.
#[inline(always)]
fn smooth_sign(v: f64, q: f64, omega: f64) -> f64 {
    let eta2 = SIGN_REGULARISATION * SIGN_REGULARISATION;
    // At rest (v = q = 0) the smallest positive denominator gives 0 / tiny = 0, without a branch.
    let denominator = v * v * (1.0 + eta2) + eta2 * omega * omega * q * q;
    let denominator = if denominator > f64::MIN_POSITIVE { denominator } else { f64::MIN_POSITIVE };
    v / denominator.sqrt()
}
