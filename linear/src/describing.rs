//! Each closed-loop mode with the inner damping's describing function at its own frequency, by
//! perturbation of the eigenvalues of the basis loop.
//!
//! The friction law's viscous equivalent at the frequency w is d_k = g_k / w
//! ([`MachineModel::inner_damping`]). The basis loop has every basis mode at its own frequency,
//! d_b,k = g_k / omega_k; the loop of a closed-loop mode whose rotating-frame frequency is w has
//! every basis mode at w, d(w) = g / w, so
//! ```text
//! d(w) - d_b = (1 / w) g - d_b,
//! ```
//! a combination of two directions fixed at a spin speed. The period map is smooth in d and
//! nearly linear in it (the flow over one period changes with d through T2 d_k / m0 against an
//! identity), so with its derivatives M_g and M_b along them (forward differences) the loop at w
//! is M + dM(w), dM(w) = (1 / w) M_g - M_b. In the eigenbasis of M (B = D^-1 M D = X Lambda X^-1,
//! Y = X^-1) the perturbation is P(w) = Y D^-1 dM(w) D X, and a closed-loop mode lambda_j moves to
//! ```text
//! lambda_j(w) = lambda_j + p_jj + sum_{i != j} p_ji p_ij / (lambda_j - lambda_i) + ...
//! ```
//! (the perturbation series of a simple eigenvalue: Wilkinson, The Algebraic Eigenvalue Problem,
//! 1965, ch. 2). The eigenvalues coupled to lambda_j by more than [`COUPLED`] times their distance
//! (a forward and a backward whirl at standstill are one double eigenvalue; near a critical speed
//! a mode's large describing function couples it to its neighbours) form its cluster C: the
//! cluster's matrix Lambda_C + P_CC, with the rest of the spectrum folded in to second order at
//! the cluster's mean eigenvalue E, K_ab += sum_{i not in C} p_ai p_ib / (E - lambda_i) (Loewdin's
//! partitioning), is diagonalised exactly, and lambda_j takes the eigenvalue of K nearest to its
//! first-order continuation lambda_j + p_jj (as [`crate::study::closed_loop_at`] takes the whole
//! loop's: when the describing function moves two close eigenvalues by more than their distance,
//! as a forward and a backward whirl at low speed, the nearest to lambda_j can be the other one's).
//!
//! Where this is not accurate (a cluster of more than [`LARGEST_CLUSTER`] eigenvalues, or one that
//! an eigenvalue outside is coupled to by more than [`COUPLED`] times its distance from E, or a
//! mode whose frequency is below [`LOWEST_FREQUENCY`] times a basis mode's, where the describing
//! function is clamped), the mode's eigenvalue is that of the loop with every basis mode
//! linearised at w, computed whole ([`crate::study::closed_loop_with`]). The linearity in d and
//! the truncation are checked against those whole loops at every mode of both example machines
//! (`linear/tests/describing.rs`).

use crate::machine::MachineModel;
use crate::modes::Spectrum;
use crate::sampled::{PeriodMap, SampledLoop};
use crate::study::LOWEST_FREQUENCY;
use faer::c64;
use faer::linalg::solvers::Solve;
use nalgebra::DMatrix;

/// The forward differences' step, relative to the basis loop's inner damping of each mode. Where
/// the basis is nearly right for a mode (w near its omega_k) its shift is the small difference of
/// the two directions' terms, whose truncation errors (proportional to the step) do not cancel:
/// 1e-2 leaves 5% of such a shift (test stand, 2302 Hz at 60 rpm), 1e-4 0.3%, and round-off
/// takes over below.
const STEP: f64 = 1e-4;

/// Eigenvalues i, j with max(|p_ij|, |p_ji|) above this times |lambda_i - lambda_j| are in one
/// cluster: outside it each term of the series is below COUPLED times the one before.
const COUPLED: f64 = 0.05;

/// The largest cluster treated by perturbation: the fold costs |C|^2 n, and beyond this about as
/// much as the whole loop.
pub const LARGEST_CLUSTER: usize = 24;

/// The perturbation of the basis loop's spectrum along the two directions of the module docs,
/// P_g = Y D^-1 M_g D X and P_b = Y D^-1 M_b D X, held by their columns of the eigenvalues of the
/// upper half plane (with Im = 0): the columns of a conjugate eigenvalue are their conjugates,
/// p(conj i, conj j) = conj p(i, j), M being real.
pub struct DampingPerturbation {
    along_g: faer::Mat<c64>,
    along_basis: faer::Mat<c64>,
    halves: ConjugateHalves,
    /// The highest frequency omega_k of a mode with inner damping (rad/s).
    highest: f64,
}

/// The derivatives M_g and M_b of the period map (module docs) of a machine's basis loop.
pub struct DampingDerivatives {
    along_g: DMatrix<f64>,
    along_basis: DMatrix<f64>,
    /// The highest frequency omega_k of a mode with inner damping (rad/s).
    highest: f64,
}

impl DampingDerivatives {
    /// The derivatives at the spin speed `omega` of the loop `lp` whose period map is `map` (the
    /// basis loop of `model`), by forward differences.
    pub fn new(model: &MachineModel, omega: f64, lp: &SampledLoop, map: &PeriodMap) -> DampingDerivatives {
        let numerators = model.inner_damping_numerators();
        let basis = model.inner_damping(None);
        let highest = model.plant.omega.iter().zip(&numerators).filter(|(_, g)| **g > 0.0).map(|(w, _)| *w).fold(0.0, f64::max);
        let h_g = STEP / highest;
        let along_g: Vec<f64> = basis.iter().zip(&numerators).map(|(d, g)| d + h_g * g).collect();
        let along_basis: Vec<f64> = basis.iter().map(|d| d * (1.0 + STEP)).collect();
        let gains = lp.gains();
        let derivative = |d: &[f64], h: f64| (model.sampled_loop_with_inner_damping(omega, d).period_map(&gains).m - &map.m) / h;
        DampingDerivatives { along_g: derivative(&along_g, h_g), along_basis: derivative(&along_basis, STEP), highest }
    }
}

impl DampingPerturbation {
    /// The perturbation of the spectrum `spectrum` of the basis loop by its `derivatives`.
    pub fn new(derivatives: &DampingDerivatives, spectrum: &Spectrum) -> DampingPerturbation {
        let halves = ConjugateHalves::of(spectrum);
        let [along_g, along_basis] = in_eigenbasis([&derivatives.along_g, &derivatives.along_basis], spectrum, &halves);
        DampingPerturbation { along_g, along_basis, halves, highest: derivatives.highest }
    }

    /// p_ij of P(w) = P_g / w - P_b.
    fn entry(&self, w: f64, i: usize, j: usize) -> c64 {
        let at = |i: usize, c: usize| self.along_g[(i, c)] * (1.0 / w) - self.along_basis[(i, c)];
        match self.halves.column[j] {
            Some(c) => at(i, c),
            None => at(self.halves.conjugate[i], self.halves.column[self.halves.conjugate[j]].expect("the conjugate is in the upper half")).conj(),
        }
    }

    /// lambda_j + p_jj at w: eigenvalue j's first-order continuation.
    pub fn first_order(&self, spectrum: &Spectrum, w: f64, j: usize) -> c64 {
        spectrum.values[j] + self.entry(w, j, j)
    }

    /// Row j and column j of P(w): p_ji and p_ij for every i.
    fn lines(&self, w: f64, j: usize) -> Lines {
        let n = self.halves.column.len();
        Lines { row: (0..n).map(|i| self.entry(w, j, i)).collect(), column: (0..n).map(|i| self.entry(w, i, j)).collect() }
    }

    /// The eigenvalues lambda_j(w) of the module docs for the members `members` (indices in
    /// `spectrum`) of one frequency w, distinct members of one cluster taking distinct eigenvalues;
    /// None where the expansion is not accurate.
    pub fn moved(&self, spectrum: &Spectrum, w: f64, members: &[usize]) -> Vec<Option<c64>> {
        if w < LOWEST_FREQUENCY * self.highest {
            return vec![None; members.len()];
        }
        let lambda = &spectrum.values;
        let mut lines: Vec<(usize, Lines)> = Vec::new();
        let mut clusters: Vec<Cluster> = Vec::new();
        members
            .iter()
            .map(|&j| {
                let c = match clusters.iter().position(|c| c.members.contains(&j)) {
                    Some(c) => c,
                    None => {
                        let members = self.cluster(lambda, w, j, &mut lines);
                        let values = (members.len() <= LARGEST_CLUSTER).then(|| cluster_matrix(lambda, &members, &lines)).flatten().map(|k| small_eigenvalues(&k));
                        let used = vec![false; values.as_ref().map_or(0, Vec::len)];
                        clusters.push(Cluster { members, values, used });
                        clusters.len() - 1
                    }
                };
                let Cluster { values, used, .. } = &mut clusters[c];
                let values = values.as_ref()?;
                let first_order = lambda[j] + lines_of(&lines, j).row[j];
                let best = (0..values.len()).filter(|&e| !used[e]).min_by(|&a, &b| (values[a] - first_order).norm_sqr().total_cmp(&(values[b] - first_order).norm_sqr()))?;
                used[best] = true;
                // A real eigenvalue can leave the real axis as one of a conjugate pair: the mode
                // is the one of the upper half plane.
                Some(if values[best].im < 0.0 { values[best].conj() } else { values[best] })
            })
            .collect()
    }

    /// The eigenvalues connected to j by couplings above [`COUPLED`] times their distance, in index
    /// order; the lines of each member added to `lines`.
    fn cluster(&self, lambda: &[c64], w: f64, j: usize, lines: &mut Vec<(usize, Lines)>) -> Vec<usize> {
        let mut cluster = vec![j];
        let mut next = 0;
        while next < cluster.len() {
            let a = cluster[next];
            if !lines.iter().any(|(i, _)| *i == a) {
                lines.push((a, self.lines(w, a)));
            }
            let of_a = lines_of(lines, a);
            let coupled: Vec<usize> = (0..lambda.len())
                .filter(|&i| !cluster.contains(&i) && of_a.coupling_sqr(i) > COUPLED * COUPLED * (lambda[a] - lambda[i]).norm_sqr())
                .collect();
            cluster.extend(coupled);
            next += 1;
        }
        cluster.sort_unstable();
        cluster
    }
}

/// A cluster of eigenvalues (module docs): its members, the eigenvalues of its matrix K (None
/// where the expansion is not accurate) and which of them a member has taken.
struct Cluster {
    members: Vec<usize>,
    values: Option<Vec<c64>>,
    used: Vec<bool>,
}

/// Row j and column j of P(w).
struct Lines {
    /// p_ji.
    row: Vec<c64>,
    /// p_ij.
    column: Vec<c64>,
}

impl Lines {
    /// The square of the coupling of eigenvalue i to j, max(|p_ij|, |p_ji|) (squares: no square
    /// roots in the inner loops).
    fn coupling_sqr(&self, i: usize) -> f64 {
        self.row[i].norm_sqr().max(self.column[i].norm_sqr())
    }
}

fn lines_of(lines: &[(usize, Lines)], j: usize) -> &Lines {
    &lines.iter().find(|(i, _)| *i == j).expect("the lines of every cluster member are computed").1
}

/// K = Lambda_C + P_CC + the second-order fold of the rest of the spectrum at the cluster's mean
/// eigenvalue E (module docs); None when an eigenvalue outside is coupled to the cluster by more
/// than [`COUPLED`] times its distance from E.
fn cluster_matrix(lambda: &[c64], cluster: &[usize], lines: &[(usize, Lines)]) -> Option<faer::Mat<c64>> {
    let mean = cluster.iter().map(|&i| lambda[i]).sum::<c64>() / cluster.len() as f64;
    let outside: Vec<usize> = (0..lambda.len()).filter(|i| !cluster.contains(i)).collect();
    let members: Vec<&Lines> = cluster.iter().map(|&a| lines_of(lines, a)).collect();
    let separated = outside.iter().all(|&i| members.iter().all(|l| l.coupling_sqr(i) <= COUPLED * COUPLED * (mean - lambda[i]).norm_sqr()));
    separated.then(|| {
        faer::Mat::from_fn(cluster.len(), cluster.len(), |a, b| {
            let (row_a, column_b) = (&members[a].row, &members[b].column);
            let diagonal = if a == b { lambda[cluster[a]] } else { c64::new(0.0, 0.0) };
            let folded: c64 = outside
                .iter()
                .map(|&i| (row_a[i] * column_b[i], mean - lambda[i]))
                .filter(|(numerator, _)| *numerator != c64::new(0.0, 0.0))
                .map(|(numerator, gap)| numerator / gap)
                .sum();
            diagonal + row_a[cluster[b]] + folded
        })
    })
}

/// The eigenvalues of the upper half plane and the conjugate of each eigenvalue, by index.
struct ConjugateHalves {
    /// The upper-half eigenvalues (Im >= 0), in index order.
    upper: Vec<usize>,
    /// column[j]: j's place in `upper`, None for Im < 0.
    column: Vec<Option<usize>>,
    /// conjugate[j]: the index of conj lambda_j (j itself when real).
    conjugate: Vec<usize>,
}

impl ConjugateHalves {
    fn of(spectrum: &Spectrum) -> ConjugateHalves {
        let values = &spectrum.values;
        let upper: Vec<usize> = (0..values.len()).filter(|&j| values[j].im >= 0.0).collect();
        let mut column = vec![None; values.len()];
        for (c, &j) in upper.iter().enumerate() {
            column[j] = Some(c);
        }
        ConjugateHalves { upper, column, conjugate: spectrum.conjugate.clone() }
    }
}

/// The columns `halves.upper` of Y D^-1 A D X of both matrices A, for the spectrum's balancing D
/// and eigenvectors X, Y = X^-1 (one factorisation of X; the real products B X_re and B X_im).
fn in_eigenbasis(a: [&DMatrix<f64>; 2], spectrum: &Spectrum, halves: &ConjugateHalves) -> [faer::Mat<c64>; 2] {
    let (d, x) = (&spectrum.scale, &spectrum.vectors);
    let (n, h) = (x.nrows(), halves.upper.len());
    let x_re = faer::Mat::<f64>::from_fn(n, h, |i, c| x[(i, halves.upper[c])].re);
    let x_im = faer::Mat::<f64>::from_fn(n, h, |i, c| x[(i, halves.upper[c])].im);
    let mut bx = faer::Mat::<c64>::zeros(n, 2 * h);
    for (k, a) in a.iter().enumerate() {
        let b = faer::Mat::<f64>::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]);
        let (re, im) = (&b * &x_re, &b * &x_im);
        for c in 0..h {
            for i in 0..n {
                bx[(i, k * h + c)] = c64::new(re[(i, c)], im[(i, c)]);
            }
        }
    }
    let both = x.partial_piv_lu().solve(&bx);
    [both.subcols(0, h).to_owned(), both.subcols(h, h).to_owned()]
}

/// The eigenvalues of a small complex matrix.
fn small_eigenvalues(k: &faer::Mat<c64>) -> Vec<c64> {
    if k.nrows() == 1 {
        return vec![k[(0, 0)]];
    }
    k.eigenvalues().expect("the QR iteration converges for a small finite matrix")
}
