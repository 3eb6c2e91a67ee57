//! The exact flow of the linear part of the modal equations, q'' + A q = 0 with
//! A = Omega + (sum_b s_b h_b h_b^T - C) / m0 for one plane: the basis oscillators Omega, minus the
//! support springs c_n that the basis contains (C = H^T c H), plus the stiffness s_b that each
//! radial axis is expected to provide: c_n for a working magnetic axis (the paper's choice of basis:
//! then A = Omega, diagonal), 0 for an axis that has failed, k for the linear bearing mode. The
//! integrator treats only the remainder F_b + s_b y_b explicitly, which stays small in every
//! configuration: a free rotor bouncing in its retainers is as accurate as a levitated one.
//!
//! A = Q diag(lambda) Q^T is decomposed once per configuration; each component turns as an
//! oscillator (lambda > 0), drifts (lambda = 0, rigid-body motion) or grows (lambda < 0).
//!
//! The explicit remainder g (an acceleration) enters by the variation-of-constants formula of a
//! force held over the step (a Gautschi-type exponential integrator): per component with
//! c = cos(w h), s = sin(w h) / w,
//!
//! ```text
//! q1 = c q0 + s v0 + (1 - c) / lambda g0
//! v1 = -lambda s q0 + c v0 + s (g0 + g1) / 2
//! ```
//!
//! It is exact for a constant g (the static deflection of a stiff mode under a steady load is
//! right whatever w h, which the impulse method, kick-drift-kick, gets wrong by the factor
//! (w h / 2) cot(w h / 2)), and it is velocity Verlet for lambda = 0.
//!
//! Components too stiff for the step (w h > [`QUASI_STATIC`], typically the static deformation
//! modes at 1e5 rad/s) follow the load quasi-statically, q = g / lambda and v = 0: held-force
//! exponential integrators go unstable near the resonances w h = pi, 2 pi, ... when the force
//! depends on the positions (the magnets' negative stiffness, the contacts), and such a mode's
//! oscillation far above every frequency of the machine carries nothing but that instability.

use super::Square;

/// w h beyond which a component is treated quasi-statically (below the first resonance, pi).
pub const QUASI_STATIC: f64 = 2.5;

/// The flow of one plane in one configuration.
#[derive(Clone, Debug)]
pub struct LinearFlow {
    /// None when A is the diagonal Omega (the nominal configuration).
    pub vectors: Option<Square>,
    /// Eigenvalues lambda_j of A (1/s^2).
    pub values: Vec<f64>,
}

/// The cosines and sines (or their hyperbolic versions) of one step length. A quasi-static
/// component has c = s / w = -w s = s / 2 = 0 and forced = 1 / lambda, so that the same formulas
/// give it q = g / lambda, v = 0 (no branch per component).
#[derive(Clone, Debug, Default)]
pub struct FlowCache {
    step: f64,
    c: Vec<f64>,
    /// The off-diagonal terms of each component's 2 x 2 flow: sin(w h) / w and -w sin(w h).
    s_over_w: Vec<f64>,
    w_s: Vec<f64>,
    /// The forced response (1 - cos(w h)) / lambda (h^2 / 2 for lambda = 0).
    forced: Vec<f64>,
    /// The held acceleration's share of the velocity, sin(w h) / (2 w).
    half_s: Vec<f64>,
}

impl FlowCache {
    /// A cache with room for n components (so that refreshing it never allocates).
    pub fn with_modes(n: usize) -> FlowCache {
        FlowCache {
            step: f64::NAN,
            c: vec![0.0; n],
            s_over_w: vec![0.0; n],
            w_s: vec![0.0; n],
            forced: vec![0.0; n],
            half_s: vec![0.0; n],
        }
    }
}

impl LinearFlow {
    /// The flow for the basis frequencies `omega` and the stiffness change `extra` (N/m, K x K).
    pub fn new(omega: &[f64], modal_mass: f64, extra: &Square) -> LinearFlow {
        let k = omega.len();
        let scale = omega.iter().map(|w| w * w).fold(1.0, f64::max);
        let negligible = extra.data.iter().all(|v| v.abs() <= 1e-12 * scale * modal_mass);
        if negligible {
            return LinearFlow { vectors: None, values: omega.iter().map(|w| w * w).collect() };
        }
        let a = faer::Mat::from_fn(k, k, |i, j| extra.data[i * k + j] / modal_mass + if i == j { omega[i] * omega[i] } else { 0.0 });
        let eig = a.self_adjoint_eigen(faer::Side::Lower).expect("the eigen-decomposition of a small symmetric matrix converges");
        let vectors = Square::from_mat(&eig.U().to_owned());
        let tiny = 1e-10 * scale;
        let values = (0..k).map(|i| if eig.S()[i].abs() < tiny { 0.0 } else { eig.S()[i] }).collect();
        LinearFlow { vectors: Some(vectors), values }
    }

    /// Advances (q, v) by h under the held acceleration g: q to its end value, v to the end value
    /// less the (not yet known) end acceleration's share, which [`LinearFlow::finish`] adds.
    /// `x`, `y`, `z` are scratch vectors of the mode count.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn advance(&self, q: &mut [f64], v: &mut [f64], g: &[f64], h: f64, cache: &mut FlowCache, x: &mut [f64], y: &mut [f64], z: &mut [f64]) {
        self.refresh(cache, h);
        match &self.vectors {
            None => turn(q, v, g, cache),
            Some(qm) => {
                qm.mul_transpose(q, x);
                qm.mul_transpose(v, y);
                qm.mul_transpose(g, z);
                turn(x, y, z, cache);
                q.fill(0.0);
                v.fill(0.0);
                qm.mul_add(1.0, x, q);
                qm.mul_add(1.0, y, v);
            }
        }
    }

    /// Adds the end acceleration g1's share s g1 / 2 to the velocities (after [`LinearFlow::advance`]).
    #[inline(always)]
    pub fn finish(&self, v: &mut [f64], g: &[f64], cache: &FlowCache, z: &mut [f64]) {
        match &self.vectors {
            None => {
                for ((vj, gj), half_s) in v.iter_mut().zip(g).zip(&cache.half_s) {
                    *vj += half_s * gj;
                }
            }
            Some(qm) => {
                qm.mul_transpose(g, z);
                for (zj, half_s) in z.iter_mut().zip(&cache.half_s) {
                    *zj *= half_s;
                }
                qm.mul_add(1.0, z, v);
            }
        }
    }

    fn refresh(&self, cache: &mut FlowCache, h: f64) {
        if cache.step == h && cache.c.len() == self.values.len() {
            return;
        }
        let n = self.values.len();
        cache.c.resize(n, 0.0);
        cache.s_over_w.resize(n, 0.0);
        cache.w_s.resize(n, 0.0);
        cache.forced.resize(n, 0.0);
        cache.half_s.resize(n, 0.0);
        for (j, &lambda) in self.values.iter().enumerate() {
            let (c, s_over_w, w_s) = if lambda > 0.0 {
                let w = lambda.sqrt();
                let (s, c) = libm::sincos(w * h);
                (c, s / w, -w * s)
            } else if lambda < 0.0 {
                let w = (-lambda).sqrt();
                let (s, c) = (libm::sinh(w * h), libm::cosh(w * h));
                (c, s / w, w * s)
            } else {
                (1.0, h, 0.0)
            };
            let quasi_static = lambda > 0.0 && lambda.sqrt() * h > QUASI_STATIC;
            if quasi_static {
                (cache.c[j], cache.s_over_w[j], cache.w_s[j], cache.half_s[j]) = (0.0, 0.0, 0.0, 0.0);
                cache.forced[j] = 1.0 / lambda;
            } else {
                (cache.c[j], cache.s_over_w[j], cache.w_s[j], cache.half_s[j]) = (c, s_over_w, w_s, 0.5 * s_over_w);
                cache.forced[j] = if lambda == 0.0 { 0.5 * h * h } else { (1.0 - c) / lambda };
            }
        }
        cache.step = h;
    }
}

/// (q, v) <- [[c, s/w], [-w s, c]] (q, v) plus the held acceleration's response, per component.
#[inline(always)]
fn turn(q: &mut [f64], v: &mut [f64], g: &[f64], cache: &FlowCache) {
    let n = q.len();
    let (v, g, c, s_over_w, w_s, forced, half_s) = (&mut v[..n], &g[..n], &cache.c[..n], &cache.s_over_w[..n], &cache.w_s[..n], &cache.forced[..n], &cache.half_s[..n]);
    for j in 0..n {
        let (q0, v0) = (q[j], v[j]);
        q[j] = c[j] * q0 + s_over_w[j] * v0 + forced[j] * g[j];
        v[j] = w_s[j] * q0 + c[j] * v0 + half_s[j] * g[j];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_load_gives_the_exact_static_deflection_of_a_stiff_mode() {
        // w h = 2 (dynamic): the impulse method would put the equilibrium at (w h / 2) cot(w h / 2)
        // = 0.64 times the static deflection; the forced flow keeps q = g / w^2 exactly. (Stiffer
        // components are quasi-static, with the same deflection by construction.)
        let w = 4e4;
        let flow = LinearFlow::new(&[w], 1.0, &Square { n: 1, data: vec![0.0] });
        let g = 3.0;
        let (mut q, mut v) = (vec![g / (w * w)], vec![0.0]);
        let (mut x, mut y, mut z) = (vec![0.0], vec![0.0], vec![0.0]);
        let mut cache = FlowCache::default();
        for _ in 0..100 {
            flow.advance(&mut q, &mut v, &[g], 5e-5, &mut cache, &mut x, &mut y, &mut z);
            flow.finish(&mut v, &[g], &cache, &mut z);
        }
        assert!((q[0] - g / (w * w)).abs() < 1e-12 * g / (w * w) && v[0].abs() < 1e-12, "{q:?} {v:?}");
    }

    #[test]
    fn flow_matches_the_closed_form_of_a_coupled_pair() {
        // A = [[2, 1], [1, 2]]: eigenvalues 1 and 3 with vectors (1, -1) and (1, 1) / sqrt 2.
        let extra = Square { n: 2, data: vec![0.0, 1.0, 1.0, 0.0] };
        let flow = LinearFlow::new(&[2f64.sqrt(), 2f64.sqrt()], 1.0, &extra);
        let (mut q, mut v) = (vec![1.0, 0.0], vec![0.0, 0.0]);
        let (mut x, mut y, mut z) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]);
        let mut cache = FlowCache::default();
        let t = 0.7;
        flow.advance(&mut q, &mut v, &[0.0, 0.0], t, &mut cache, &mut x, &mut y, &mut z);
        let (c1, c3) = (t.cos(), (3f64.sqrt() * t).cos());
        assert!((q[0] - 0.5 * (c1 + c3)).abs() < 1e-14 && (q[1] - 0.5 * (c3 - c1)).abs() < 1e-14, "{q:?}");
    }

    #[test]
    fn rigid_and_unstable_components() {
        // A = 0: free drift; A = -1: hyperbolic growth.
        for (omega2, expected) in [(0.0f64, 1.0 + 2.0), (-1.0f64, 2.0f64.cosh() + 2.0f64.sinh())] {
            let extra = Square { n: 1, data: vec![omega2 - 1.0] };
            let flow = LinearFlow::new(&[1.0], 1.0, &extra);
            let (mut q, mut v) = (vec![1.0], vec![1.0]);
            let (mut x, mut y, mut z) = (vec![0.0], vec![0.0], vec![0.0]);
            flow.advance(&mut q, &mut v, &[0.0], 2.0, &mut FlowCache::default(), &mut x, &mut y, &mut z);
            assert!((q[0] - expected).abs() < 1e-12, "{omega2}: {}", q[0]);
        }
    }
}
