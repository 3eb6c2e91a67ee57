//! The closed-loop modes of a period map: eigenvalues lambda of M as continuous-time
//! s = ln(lambda) / T2, their frequency, damping ratio and logarithmic decrement, the whirl
//! direction and the rotor mode each mostly belongs to.

use crate::plant::RotorLayout;
use crate::sampled::PeriodMap;
use faer::c64;
use nalgebra::DMatrix;

/// Eigenvalues of modulus below this are the loop's dead-beat states (a delay line with nothing
/// behind it): they have no frequency and are not listed as modes.
pub const DEAD_BEAT: f64 = 1e-12;

/// The faer copy of a nalgebra matrix.
pub fn to_faer(m: &DMatrix<f64>) -> faer::Mat<f64> {
    faer::Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// A square matrix balanced by a diagonal similarity of powers of 2, B = D^-1 X D (the
/// Parlett-Reinsch iteration): the loop's states mix metres, metres per second, webers and
/// amperes, and balancing makes the eigenvalues accurate to round-off relative to each one's
/// own size instead of to the largest entry.
pub struct Balanced {
    pub matrix: faer::Mat<f64>,
    /// D.
    pub scale: Vec<f64>,
}

impl Balanced {
    pub fn new(x: &DMatrix<f64>) -> Balanced {
        let n = x.nrows();
        let mut a = to_faer(x);
        let mut scale = vec![1.0; n];
        let mut converged = false;
        while !converged {
            converged = true;
            for i in 0..n {
                let (mut c, mut r) = (0.0, 0.0);
                for j in (0..n).filter(|&j| j != i) {
                    c += a[(j, i)].abs();
                    r += a[(i, j)].abs();
                }
                if c == 0.0 || r == 0.0 {
                    continue;
                }
                let s = c + r;
                let mut f = 1.0;
                while c < r / 2.0 {
                    f *= 2.0;
                    c *= 4.0;
                }
                while c > 2.0 * r {
                    f /= 2.0;
                    c /= 4.0;
                }
                if (c + r) / f < 0.95 * s {
                    converged = false;
                    scale[i] *= f;
                    for j in 0..n {
                        a[(i, j)] /= f;
                        a[(j, i)] *= f;
                    }
                }
            }
        }
        Balanced { matrix: a, scale }
    }
}

/// The eigenvalues (and, if asked, the eigenvectors as columns) of a real square matrix, by the
/// Hessenberg reduction and the unblocked double-shift QR iteration of faer. Its multishift QR
/// with aggressive early deflation, the default above 75 rows, fails to terminate on some of the
/// loop's period maps (the RSM at A_pr = 12000 A/m, B_dif = 10 A s/m), so the unblocked
/// iteration is used at every size: O(n^3) all the same.
pub fn eigen_real(a: faer::MatRef<'_, f64>, vectors: bool) -> (Vec<c64>, Option<faer::Mat<c64>>) {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::{evd_real, evd_scratch, ComputeEigenvectors, EvdParams};
    let n = a.nrows();
    let mut params = <EvdParams as faer::Auto<f64>>::auto();
    params.schur.blocking_threshold = usize::MAX;
    let (mut re, mut im) = (faer::diag::Diag::<f64>::zeros(n), faer::diag::Diag::<f64>::zeros(n));
    let mut u = vectors.then(|| faer::Mat::<f64>::zeros(n, n));
    let want = if vectors { ComputeEigenvectors::Yes } else { ComputeEigenvectors::No };
    let mut buffer = MemBuffer::new(evd_scratch::<f64>(n, ComputeEigenvectors::No, want, faer::Par::Seq, faer::Spec::new(params)));
    evd_real(a, re.as_mut(), im.as_mut(), None, u.as_mut().map(|u| u.as_mut()), faer::Par::Seq, MemStack::new(&mut buffer), faer::Spec::new(params))
        .expect("the QR iteration converges for a finite matrix");
    let values: Vec<c64> = (0..n).map(|j| c64::new(re[j], im[j])).collect();
    let complex = u.map(|u| {
        let mut v = faer::Mat::<c64>::zeros(n, n);
        let mut j = 0;
        while j < n {
            if im[j] == 0.0 {
                for i in 0..n {
                    v[(i, j)] = c64::new(u[(i, j)], 0.0);
                }
                j += 1;
            } else {
                for i in 0..n {
                    v[(i, j)] = c64::new(u[(i, j)], u[(i, j + 1)]);
                    v[(i, j + 1)] = c64::new(u[(i, j)], -u[(i, j + 1)]);
                }
                j += 2;
            }
        }
        v
    });
    (values, complex)
}

/// Every eigenvalue of a real square matrix.
pub fn eigenvalues(m: &DMatrix<f64>) -> Vec<c64> {
    if m.nrows() == 0 {
        return Vec::new();
    }
    eigen_real(Balanced::new(m).matrix.as_ref(), false).0
}

/// Inverse iterations at most in [`nearest_eigenvalue`].
const INVERSE_ITERATIONS: usize = 40;

/// The LU factors of B - sigma I, for inverse iteration at the shift sigma.
fn shifted_lu(b: &faer::Mat<f64>, sigma: c64) -> faer::linalg::solvers::PartialPivLu<c64> {
    let n = b.nrows();
    faer::Mat::<c64>::from_fn(n, n, |i, j| c64::new(b[(i, j)], 0.0) - if i == j { sigma } else { c64::new(0.0, 0.0) }).partial_piv_lu()
}

/// One step of inverse iteration: (B - sigma I)^-1 x, of unit length.
fn inverse_step(lu: &faer::linalg::solvers::PartialPivLu<c64>, x: &faer::Mat<c64>) -> faer::Mat<c64> {
    use faer::linalg::solvers::Solve;
    let y = lu.solve(x);
    &y * faer::Scale(c64::new(y.norm_l2().recip(), 0.0))
}

/// The eigenvalue of a real square matrix nearest to `sigma`, by inverse iteration with the fixed
/// shift sigma on the balanced matrix (the Rayleigh quotient x^H B x of the unit iterate for the
/// estimate); None unless it has converged to an eigenpair (residual |B x - lambda x| below
/// 1e-12 |B|_F) within [`INVERSE_ITERATIONS`] (the second nearest about as near as the nearest,
/// say).
pub fn nearest_eigenvalue(m: &DMatrix<f64>, sigma: c64) -> Option<c64> {
    let n = m.nrows();
    let b = Balanced::new(m).matrix;
    let lu = shifted_lu(&b, sigma);
    let mut x = faer::Mat::<c64>::from_fn(n, 1, |i, _| c64::new(1.0, (i as f64 * 0.618_033_988_749_895).fract()));
    x /= faer::Scale(c64::new(x.norm_l2(), 0.0));
    let (norm, b) = (b.norm_l2(), b.as_ref().map(|v| c64::new(*v, 0.0)));
    for _ in 0..INVERSE_ITERATIONS {
        x = inverse_step(&lu, &x);
        let bx = &b * &x;
        let lambda: c64 = (0..n).map(|i| x[(i, 0)].conj() * bx[(i, 0)]).sum();
        let residual = (0..n).map(|i| (bx[(i, 0)] - x[(i, 0)] * lambda).norm_sqr()).sum::<f64>().sqrt();
        if residual <= 1e-12 * norm {
            return Some(lambda);
        }
    }
    None
}

/// The index of the conjugate of each eigenvalue of a real matrix (itself for a real one).
pub fn conjugate_indices(values: &[c64]) -> Vec<usize> {
    (0..values.len())
        .map(|j| {
            if values[j].im == 0.0 {
                j
            } else {
                (0..values.len()).find(|&p| p != j && values[p] == values[j].conj()).expect("the eigenvalues of a real matrix come in conjugate pairs")
            }
        })
        .collect()
}

/// The largest eigenvalue modulus.
pub fn spectral_radius(m: &DMatrix<f64>) -> f64 {
    eigenvalues(m).iter().map(|z| z.norm()).fold(0.0, f64::max)
}

/// The whirl of a closed-loop mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Whirl {
    /// With the spin (from +y towards +z).
    Forward,
    Backward,
    /// Straight-line motion (equal forward and backward parts, e.g. one plane only).
    Planar,
    /// A real eigenvalue, or no rotor motion in the eigenvector.
    None,
}

impl Whirl {
    pub fn name(self) -> &'static str {
        match self {
            Whirl::Forward => "forward",
            Whirl::Backward => "backward",
            Whirl::Planar => "planar",
            Whirl::None => "none",
        }
    }
}

/// One closed-loop mode (one of each complex-conjugate pair: Im s >= 0).
#[derive(Clone, Debug, PartialEq)]
pub struct ClosedLoopMode {
    /// The eigenvalue of the period map.
    pub lambda: c64,
    /// s = ln(lambda) / T2 (1/s).
    pub s: c64,
    pub frequency_hz: f64,
    /// zeta = -Re s / |s|.
    pub damping_ratio: f64,
    /// delta = -2 pi Re s / Im s (infinite for a real eigenvalue).
    pub log_decrement: f64,
    pub whirl: Whirl,
    /// The rotor mode (index in the modal basis) with the largest share of the modal energy
    /// m0 (|q'|^2 + omega_k^2 |q|^2) of the eigenvector, and that share; None without rotor motion.
    pub rotor_mode: Option<(usize, f64)>,
    /// Every dynamic rotor mode's share of that energy: (index in the basis, share).
    pub rotor_shares: Vec<(usize, f64)>,
}

impl ClosedLoopMode {
    fn new(lambda: c64, t2: f64) -> ClosedLoopMode {
        let s = c64::new(lambda.norm().ln() / t2, lambda.im.atan2(lambda.re) / t2);
        let frequency_hz = s.im.abs() / (2.0 * std::f64::consts::PI);
        let damping_ratio = -s.re / s.norm();
        let log_decrement = if s.im.abs() > 0.0 { -2.0 * std::f64::consts::PI * s.re / s.im.abs() } else { f64::INFINITY };
        ClosedLoopMode { lambda, s, frequency_hz, damping_ratio, log_decrement, whirl: Whirl::None, rotor_mode: None, rotor_shares: Vec::new() }
    }

    /// Moves the mode to the eigenvalue `lambda` (its frequency, damping and decrement with it;
    /// the whirl and the rotor shares kept).
    pub fn set_eigenvalue(&mut self, lambda: c64, t2: f64) {
        let moved = ClosedLoopMode::new(lambda, t2);
        (self.lambda, self.s, self.frequency_hz, self.damping_ratio, self.log_decrement) = (moved.lambda, moved.s, moved.frequency_hz, moved.damping_ratio, moved.log_decrement);
    }

    /// Whether the mode grows (|lambda| >= 1).
    pub fn unstable(&self) -> bool {
        self.lambda.norm() >= 1.0
    }
}

/// The eigen-decomposition of a balanced period map: B = D^-1 M D = X diag(values) X^-1.
pub struct Spectrum {
    pub values: Vec<c64>,
    /// X: the eigenvectors of B as columns (those of M are D X), each of unit length.
    pub vectors: faer::Mat<c64>,
    /// D.
    pub scale: Vec<f64>,
    /// B.
    pub balanced: faer::Mat<f64>,
    /// The index of each eigenvalue's conjugate ([`conjugate_indices`]).
    pub conjugate: Vec<usize>,
}

/// An eigenvector whose residual |B x - lambda x| exceeds this times |B|_F |x| is refined.
const ACCURATE_VECTOR: f64 = 1e-11;

impl Spectrum {
    /// The eigenvalues and eigenvectors of M. The eigenvectors of a (nearly) multiple eigenvalue
    /// from the QR iteration's back-substitution can be far from eigenvectors (at standstill every
    /// mode of a symmetric machine is double); each whose residual exceeds [`ACCURATE_VECTOR`] is
    /// refined by two steps of inverse iteration at its eigenvalue, which keeps its component in
    /// the eigenspace (independent of the other vectors there) and removes the rest.
    pub fn of(m: &DMatrix<f64>) -> Spectrum {
        let balanced = Balanced::new(m);
        let (values, vectors) = eigen_real(balanced.matrix.as_ref(), true);
        let conjugate = conjugate_indices(&values);
        let mut spectrum = Spectrum { values, vectors: vectors.expect("asked for"), scale: balanced.scale, balanced: balanced.matrix, conjugate };
        spectrum.normalise();
        spectrum.refine_inaccurate_vectors();
        spectrum
    }

    fn normalise(&mut self) {
        for j in 0..self.vectors.ncols() {
            let length = self.vectors.col(j).norm_l2();
            if length > 0.0 {
                for i in 0..self.vectors.nrows() {
                    self.vectors[(i, j)] /= length;
                }
            }
        }
    }

    /// |B x_j - lambda_j x_j| / (|B|_F |x_j|) of the eigenvectors of the upper half plane (Im >= 0;
    /// a conjugate's is the same), by index.
    pub fn residuals(&self) -> Vec<(usize, f64)> {
        let x = &self.vectors;
        let upper: Vec<usize> = (0..x.ncols()).filter(|&j| self.values[j].im >= 0.0).collect();
        let re = faer::Mat::<f64>::from_fn(x.nrows(), upper.len(), |i, c| x[(i, upper[c])].re);
        let im = faer::Mat::<f64>::from_fn(x.nrows(), upper.len(), |i, c| x[(i, upper[c])].im);
        let (b_re, b_im) = (&self.balanced * &re, &self.balanced * &im);
        let norm = self.balanced.norm_l2();
        upper
            .iter()
            .enumerate()
            .map(|(c, &j)| {
                let r: f64 = (0..x.nrows()).map(|i| (c64::new(b_re[(i, c)], b_im[(i, c)]) - x[(i, j)] * self.values[j]).norm_sqr()).sum();
                (j, r.sqrt() / norm)
            })
            .collect()
    }

    /// Y = X^-1: its rows are the left eigenvectors of B, y_j x_j = 1.
    pub fn left_vectors(&self) -> faer::Mat<c64> {
        use faer::linalg::solvers::Solve;
        let n = self.vectors.nrows();
        self.vectors.partial_piv_lu().solve(faer::Mat::<c64>::identity(n, n))
    }

    /// lambda_j + y_j D^-1 dM D x_j: eigenvalue j of M + dM to first order (`left` from
    /// [`Spectrum::left_vectors`]).
    pub fn first_order(&self, left: &faer::Mat<c64>, difference: &DMatrix<f64>, j: usize) -> c64 {
        let (d, n) = (&self.scale, self.vectors.nrows());
        let shift: c64 = (0..n)
            .map(|r| {
                let row: c64 = (0..n).map(|c| self.vectors[(c, j)] * (difference[(r, c)] * d[c] / d[r])).sum();
                left[(j, r)] * row
            })
            .sum();
        self.values[j] + shift
    }

    /// Inverse iteration on every inaccurate eigenvector of the upper half plane, its conjugate
    /// partner set to its conjugate.
    fn refine_inaccurate_vectors(&mut self) {
        let n = self.vectors.nrows();
        for j in self.residuals().into_iter().filter(|(_, r)| *r > ACCURATE_VECTOR).map(|(j, _)| j) {
            let lu = shifted_lu(&self.balanced, self.values[j]);
            let mut x = self.vectors.col(j).as_mat().to_owned();
            for _ in 0..2 {
                x = inverse_step(&lu, &x);
            }
            let p = self.conjugate[j];
            for i in 0..n {
                self.vectors[(i, j)] = x[(i, 0)];
                self.vectors[(i, p)] = x[(i, 0)].conj();
            }
        }
    }
}

/// The modes of a period map with sampling period `t2`, least damped (largest |lambda|) first;
/// `layout` locates the rotor's modal coordinates for the whirl and the attribution.
pub fn closed_loop_modes(map: &PeriodMap, t2: f64, layout: Option<&RotorLayout>) -> Vec<ClosedLoopMode> {
    if map.m.nrows() == 0 {
        return Vec::new();
    }
    modes_of(&Spectrum::of(&map.m), t2, layout).into_iter().map(|(_, mode)| mode).collect()
}

/// The modes of a spectrum as [`closed_loop_modes`], each with the index of its eigenvalue.
pub fn modes_of(spectrum: &Spectrum, t2: f64, layout: Option<&RotorLayout>) -> Vec<(usize, ClosedLoopMode)> {
    let (values, vectors, scale) = (&spectrum.values, &spectrum.vectors, &spectrum.scale);
    let mut modes: Vec<(usize, ClosedLoopMode)> = (0..values.len())
        .filter(|&i| values[i].im >= 0.0 && values[i].norm() > DEAD_BEAT)
        .map(|i| {
            let mut mode = ClosedLoopMode::new(values[i], t2);
            if let Some(layout) = layout {
                let v = |k: usize| vectors[(k, i)] * scale[k];
                describe_rotor_motion(&mut mode, layout, v);
            }
            (i, mode)
        })
        .collect();
    modes.sort_by(|(_, a), (_, b)| least_damped_first(a, b));
    modes
}

/// Largest |lambda| first, then by frequency.
pub fn sort_least_damped_first(modes: &mut [ClosedLoopMode]) {
    modes.sort_by(least_damped_first);
}

fn least_damped_first(a: &ClosedLoopMode, b: &ClosedLoopMode) -> std::cmp::Ordering {
    b.lambda.norm().total_cmp(&a.lambda.norm()).then(a.frequency_hz.total_cmp(&b.frequency_hz))
}

/// The whirl and the dominant rotor mode of an eigenvector `v` (state index -> component; the
/// plant's states come first in the kept state).
fn describe_rotor_motion(mode: &mut ClosedLoopMode, layout: &RotorLayout, v: impl Fn(usize) -> c64) {
    let i = c64::new(0.0, 1.0);
    let (mut forward, mut backward) = (0.0, 0.0);
    let mut energies: Vec<(usize, f64)> = Vec::with_capacity(layout.len());
    for (j, &(k, omega)) in layout.modes.iter().enumerate() {
        let [ia, ib, iva, ivb] = layout.indices(j);
        let (a, b) = (v(ia), v(ib));
        forward += (a + i * b).norm_sqr();
        backward += (a - i * b).norm_sqr();
        energies.push((k, v(iva).norm_sqr() + v(ivb).norm_sqr() + omega * omega * (a.norm_sqr() + b.norm_sqr())));
    }
    let total: f64 = energies.iter().map(|(_, e)| e).sum();
    if total > 0.0 {
        mode.rotor_shares = energies.iter().map(|&(k, e)| (k, e / total)).collect();
        mode.rotor_mode = mode.rotor_shares.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1));
    }
    mode.whirl = if mode.s.im == 0.0 || forward + backward == 0.0 {
        Whirl::None
    } else if (forward - backward).abs() <= 1e-6 * (forward + backward) {
        Whirl::Planar
    } else if forward > backward {
        Whirl::Forward
    } else {
        Whirl::Backward
    };
}
