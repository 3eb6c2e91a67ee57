//! The lowest eigenpairs of the banded pencil K phi = lambda M phi without O(n^3) work: subspace
//! iteration (Bathe, "Finite Element Procedures", 2nd ed., section 11.6) on the shift-inverted
//! operator T = (K + sigma M)^-1 M, with a Sturm sequence check (section 11.4.3) that no eigenvalue
//! below the wanted ones was missed.
//!
//! One iteration, with X the current M-orthonormal Ritz vectors and Y = M X:
//!
//! ```text
//! (K + sigma M) Xb = Y                            banded LDL^T solve, O(n p)
//! Yb = M Xb                                       banded product, O(n p)
//! Kr = Xb^T Y  (= Xb^T (K + sigma M) Xb),  Mr = Xb^T Yb      O(n p^2)
//! Kr Q = Mr Q Theta,  Q^T Mr Q = I               p x p, Cholesky of Mr and Jacobi
//! X = Xb Q,  Y = M X                              O(n p^2), O(n p)
//! ```
//!
//! Theta holds the Ritz values of the shifted pencil, theta = lambda + sigma. The shift sigma > 0
//! (the one of [`crate::modal::generalized_eigen`]) keeps K + sigma M positive definite for a free
//! rotor whose rigid-body modes sit at lambda = 0. Column i of X converges to the i-th eigenvector
//! with the rate (lambda_i + sigma) / (lambda_p+1 + sigma) per iteration; p = min(2 K, K + 8) vectors
//! are iterated for K wanted ones (Bathe's choice). The vectors are kept dof-major ([`Block`]) so
//! that the banded kernels run over contiguous rows of p numbers, and every dense product is a
//! single matrix multiplication.
//!
//! Convergence is declared when the Ritz values of two consecutive iterations agree to 1e-13 and
//! the residuals of the wanted pairs, relative to the norm of T, are below 1e-13 (a few eps: the
//! rounding level of the banded solves); the vectors of the next Rayleigh-Ritz step are returned.

use crate::band::{BandLdlt, Block, SymBand};
use crate::fe::ModelError;
use crate::modal::{generalized_eigen, spectral_shift};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::{solve_lower_triangular_in_place, solve_upper_triangular_in_place};
use faer::{Accum, Mat, Par, Side};

/// Convergence: the residual of each wanted Ritz pair relative to ||T|| (see [`max_residual`]; it
/// bounds the error of the vector against the gap to the other eigenvalues), and the relative change
/// of its Ritz value between iterations.
const RESIDUAL_TOLERANCE: f64 = 1e-13;
const VALUE_TOLERANCE: f64 = 1e-13;
const MAX_ITERATIONS: usize = 300;
/// Sweeps of [`jacobi_eigen`]: it converges quadratically, a few sweeps even from a random start.
const MAX_SWEEPS: usize = 60;

/// Ritz values closer than this (relative) count as one cluster in the Sturm check.
const CLUSTER: f64 = 1e-6;

/// The `count` lowest eigenvalues of K phi = lambda M phi, ascending, and their M-orthonormal
/// eigenvectors (columns), as [`generalized_eigen`] gives them, for banded K and M.
pub fn lowest_eigenpairs(stiffness: &SymBand, mass: &SymBand, count: usize) -> Result<(Vec<f64>, Mat<f64>), ModelError> {
    let n = stiffness.nrows();
    assert!(count >= 1 && count <= n, "asked for {count} of {n} eigenpairs");
    let p = (2 * count).min(count + 8);
    // A block of more than half the space converges no faster than the dense solution costs, and
    // its upper vectors, driven towards the lowest modes at ratios down to 1e-10 per iteration,
    // lose their independence in round-off.
    if 2 * p >= n {
        return dense_lowest(stiffness, mass, count);
    }
    let mut sigma = spectral_shift(stiffness.trace(), mass.trace())?;
    let mut shifted = stiffness.combination(1.0, mass, sigma).ldlt();
    if !shifted.is_positive_definite() {
        return Err(ModelError("the stiffness matrix is not positive semi-definite (a negative stiffness?)".into()));
    }
    let mut x = start_vectors(mass, p);
    let mut y = mass.mul_block(&x);
    let mut theta: Vec<f64> = Vec::new();
    let mut settled = false;
    for _ in 0..MAX_ITERATIONS {
        let mut xb = y.clone();
        shifted.solve_block(&mut xb);
        let mut yb = mass.mul_block(&xb);
        let converged = settled && max_residual(&theta[..count], &x, &y, &xb, &yb) < RESIDUAL_TOLERANCE;
        normalise_columns(&mut xb, &mut yb, &mut y);
        let (mut next, q) = rayleigh_ritz(&xb, &y, &yb)?;
        x = product(&xb, &q);
        y = mass.mul_block(&x);
        settled = !theta.is_empty() && (0..count).all(|i| (next[i] - theta[i]).abs() <= VALUE_TOLERANCE * next[i]);
        if let Some((lower, factor)) = lower_shift(stiffness, mass, sigma, next[count - 1] - sigma) {
            next.iter_mut().for_each(|t| *t += lower - sigma);
            (sigma, shifted, settled) = (lower, factor, false);
        }
        theta = next;
        if converged {
            sturm_check(stiffness, mass, &theta, sigma, count)?;
            let values = theta[..count].iter().map(|t| t - sigma).collect();
            return Ok((values, x.as_mat().subcols(0, count).to_owned()));
        }
    }
    Err(ModelError(format!("the subspace iteration for {count} modes did not converge in {MAX_ITERATIONS} iterations")))
}

/// A shift above this fraction of the highest wanted eigenvalue is lowered to [`SHIFT_FRACTION`]
/// of it.
const SHIFT_CEILING: f64 = 0.1;
const SHIFT_FRACTION: f64 = 0.01;

/// A lower shift and its factor when `sigma` is large against `wanted`, the Ritz estimate of the
/// highest wanted eigenvalue (an upper bound of it). The trace shift of [`spectral_shift`] grows
/// with the fourth power of the element count (the rotational stiffness of an element of length
/// l goes as 1 / l, its rotary inertia as l^3) while the wanted eigenvalues stay put, and each
/// iteration gains only the factor (lambda_i + sigma) / (lambda_p+1 + sigma): on a fine mesh the
/// iteration would stall. With sigma a hundredth of the wanted eigenvalues the iteration count
/// does not depend on the mesh, and the work grows linearly with the element count.
fn lower_shift(stiffness: &SymBand, mass: &SymBand, sigma: f64, wanted: f64) -> Option<(f64, BandLdlt)> {
    if !(wanted > 0.0 && sigma > SHIFT_CEILING * wanted) {
        return None;
    }
    let lower = SHIFT_FRACTION * wanted;
    let factor = stiffness.combination(1.0, mass, lower).ldlt();
    factor.is_positive_definite().then_some((lower, factor))
}

/// The dense reference solver, for models too small for a subspace of p < n vectors.
fn dense_lowest(stiffness: &SymBand, mass: &SymBand, count: usize) -> Result<(Vec<f64>, Mat<f64>), ModelError> {
    let (mut values, vectors) = generalized_eigen(stiffness.to_dense().as_ref(), mass.to_dense().as_ref())?;
    values.truncate(count);
    Ok((values, vectors.subcols(0, count).to_owned()))
}

/// Starting subspace (Bathe's choice for the first vector, the diagonal of M, which excites every
/// dof in proportion to its mass), then deterministic pseudo-random vectors, which have a
/// component along every eigenvector.
fn start_vectors(mass: &SymBand, p: usize) -> Block {
    Block::from_fn(mass.nrows(), p, |i, j| if j == 0 { mass[(i, i)] } else { uniform(i, j) })
}

/// A number in [-1, 1) from the splitmix64 hash of (i, j).
fn uniform(i: usize, j: usize) -> f64 {
    let mut z = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (j as u64).wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// The largest residual ||T x_i - x_i / theta_i||_M of the wanted Ritz pairs relative to the norm
/// ||T||_M = 1 / theta_0 of the operator (X M-orthonormal, Xb = T X), evaluated as
/// (theta_0 / theta_i) sqrt((theta_i Xb_i - X_i)^T (theta_i Yb_i - Y_i)). Measured against ||T||
/// it is a backward error, which rounding keeps at a few eps: the solves with K + sigma M carry
/// errors of the order eps ||T|| into every column.
fn max_residual(theta: &[f64], x: &Block, y: &Block, xb: &Block, yb: &Block) -> f64 {
    let mut squares = vec![0.0; theta.len()];
    for i in 0..x.nrows() {
        let (x, y, xb, yb) = (x.row(i), y.row(i), xb.row(i), yb.row(i));
        for (c, (s, t)) in squares.iter_mut().zip(theta).enumerate() {
            *s += (t * xb[c] - x[c]) * (t * yb[c] - y[c]);
        }
    }
    squares.iter().zip(theta).map(|(s, t)| theta[0] / t * s.max(0.0).sqrt()).fold(0.0, f64::max)
}

/// Scales each column of Xb to unit M-norm (and Yb = M Xb, and Y = (K + sigma M) Xb with it), so
/// that the reduced matrices stay well scaled however far apart the Ritz values are.
fn normalise_columns(xb: &mut Block, yb: &mut Block, y: &mut Block) {
    let width = xb.width;
    let mut norms = vec![0.0; width];
    for i in 0..xb.nrows() {
        for ((s, a), b) in norms.iter_mut().zip(xb.row(i)).zip(yb.row(i)) {
            *s += a * b;
        }
    }
    let scales: Vec<f64> = norms.iter().map(|s| 1.0 / s.sqrt()).collect();
    for block in [xb, yb, y] {
        for row in block.data.chunks_exact_mut(width) {
            row.iter_mut().zip(&scales).for_each(|(v, s)| *v *= s);
        }
    }
}

/// The Ritz values (ascending) and Mr-orthonormal coefficients Q of the subspace Xb, from
/// Kr = Xb^T Y and Mr = Xb^T Yb, by [`reduced_eigen`].
fn rayleigh_ritz(xb: &Block, y: &Block, yb: &Block) -> Result<(Vec<f64>, Mat<f64>), ModelError> {
    reduced_eigen(transpose_product(xb, y), transpose_product(xb, yb))
}

/// Kr Q = Mr Q Theta with Q^T Mr Q = I for the small symmetric matrices of a Rayleigh-Ritz step
/// (symmetrised first): with Mr = L L^T, the eigenvectors V of C = L^-1 Kr L^-T by
/// [`jacobi_eigen`] give Q = L^-T V.
///
/// In a Rayleigh-Ritz step Mr is close to I and Kr close to diagonal, with entries that span many
/// orders of magnitude; Jacobi's method keeps every Ritz value to high relative accuracy there
/// (Demmel and Veselic, SIAM J. Matrix Anal. Appl. 13, 1992), where a tridiagonal QR would only
/// keep the largest ones, or the shift-invert [`generalized_eigen`] only the smallest, and it
/// needs one or two sweeps on a nearly diagonal matrix.
pub(crate) fn reduced_eigen(reduced_k: Mat<f64>, reduced_m: Mat<f64>) -> Result<(Vec<f64>, Mat<f64>), ModelError> {
    let llt = symmetric_part(reduced_m)
        .llt(Side::Lower)
        .map_err(|_| ModelError("the Rayleigh-Ritz basis vectors are not linearly independent".into()))?;
    let l = llt.L();
    let mut half = symmetric_part(reduced_k);
    solve_lower_triangular_in_place(l, half.as_mut(), Par::Seq);
    let mut c = half.transpose().to_owned();
    solve_lower_triangular_in_place(l, c.as_mut(), Par::Seq);
    let (values, mut q) = jacobi_eigen(symmetric_part(c))?;
    solve_upper_triangular_in_place(l.transpose(), q.as_mut(), Par::Seq);
    Ok((values, q))
}

/// Eigenvalues (ascending) and orthonormal eigenvectors of a symmetric matrix by the cyclic Jacobi
/// method (Golub and Van Loan, "Matrix Computations", section 8.5): each rotation J in the plane
/// (p, q), with tau = (a_qq - a_pp) / (2 a_pq), t = sign(tau) / (|tau| + sqrt(1 + tau^2)),
/// c = 1 / sqrt(1 + t^2), s = t c, zeroes a_pq in J^T A J. Sweeps go on until no off-diagonal entry
/// exceeds eps sqrt(|a_pp a_qq|), the test that gives the eigenvalues to high relative accuracy.
/// A and V are kept column-major in plain vectors so that a rotation of two columns is one pass
/// over two contiguous slices.
fn jacobi_eigen(matrix: Mat<f64>) -> Result<(Vec<f64>, Mat<f64>), ModelError> {
    let n = matrix.nrows();
    let mut a: Vec<f64> = (0..n * n).map(|k| matrix[(k % n, k / n)]).collect();
    let mut v: Vec<f64> = (0..n * n).map(|k| f64::from(k % n == k / n)).collect();
    let mut converged = false;
    for _ in 0..MAX_SWEEPS {
        let mut rotated = false;
        for q in 1..n {
            for p in 0..q {
                let (app, aqq, apq) = (a[p * n + p], a[q * n + q], a[q * n + p]);
                if apq == 0.0 || apq.abs() <= f64::EPSILON * (app * aqq).abs().sqrt() {
                    continue;
                }
                rotated = true;
                let tau = (aqq - app) / (2.0 * apq);
                let t = tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                rotate_columns(&mut v, n, p, q, c, t * c);
                rotate_symmetric(&mut a, n, p, q, c, t);
            }
        }
        if !rotated {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(ModelError(format!("the Jacobi eigenvalue iteration did not converge in {MAX_SWEEPS} sweeps")));
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| a[i * n + i].total_cmp(&a[j * n + j]));
    let values = order.iter().map(|&i| a[i * n + i]).collect();
    Ok((values, Mat::from_fn(n, n, |r, c| v[order[c] * n + r])))
}

/// Columns p < q of A J for the rotation J = [[c, s], [-s, c]] in the plane (p, q), A n x n
/// column-major.
fn rotate_columns(a: &mut [f64], n: usize, p: usize, q: usize, c: f64, s: f64) {
    let (left, right) = a.split_at_mut(q * n);
    for (x, y) in left[p * n..(p + 1) * n].iter_mut().zip(&mut right[..n]) {
        (*x, *y) = (c * *x - s * *y, s * *x + c * *y);
    }
}

/// A = J^T A J for a symmetric A and the rotation with t = tan that zeroes a_pq: entries off rows
/// and columns p, q are those of A J, the 2 x 2 block becomes diag(a_pp - t a_pq, a_qq + t a_pq),
/// and rows p, q follow by symmetry.
fn rotate_symmetric(a: &mut [f64], n: usize, p: usize, q: usize, c: f64, t: f64) {
    let (app, aqq, apq) = (a[p * n + p], a[q * n + q], a[q * n + p]);
    rotate_columns(a, n, p, q, c, t * c);
    (a[p * n + p], a[q * n + q], a[q * n + p], a[p * n + q]) = (app - t * apq, aqq + t * apq, 0.0, 0.0);
    for k in 0..n {
        (a[k * n + p], a[k * n + q]) = (a[p * n + k], a[q * n + k]);
    }
}

/// A^T B.
fn transpose_product(a: &Block, b: &Block) -> Mat<f64> {
    let mut out = Mat::zeros(a.width, b.width);
    matmul(out.as_mut(), Accum::Replace, a.as_mat().transpose(), b.as_mat(), 1.0, Par::Seq);
    out
}

/// A Q.
fn product(a: &Block, q: &Mat<f64>) -> Block {
    let mut out = Block::zeros(a.nrows(), q.ncols());
    matmul(out.as_mat_mut(), Accum::Replace, a.as_mat(), q.as_ref(), 1.0, Par::Seq);
    out
}

fn symmetric_part(a: Mat<f64>) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| 0.5 * (a[(i, j)] + a[(j, i)]))
}

/// Sturm sequence check: the number of negative pivots of the LDL^T factorisation of K - tau M is
/// the number of eigenvalues below tau (Sylvester's law of inertia). `shifted_values` are the
/// ascending Ritz values theta = lambda + sigma of the whole subspace, the first `count` of them the
/// converged lowest ones. The cut tau lies in the middle of the first gap above the `count`-th
/// value (values within [`CLUSTER`] of it count with it, so a multiple eigenvalue is not split);
/// since Ritz values never lie below the eigenvalues they approximate, a count of eigenvalues below
/// tau that exceeds the Ritz values below tau means the iteration missed one.
pub(crate) fn sturm_check(
    stiffness: &SymBand,
    mass: &SymBand,
    shifted_values: &[f64],
    sigma: f64,
    count: usize,
) -> Result<(), ModelError> {
    let wanted = shifted_values[count - 1];
    let below = count + shifted_values[count..].iter().take_while(|&&t| t <= wanted * (1.0 + CLUSTER)).count();
    let cut = match shifted_values.get(below) {
        Some(&next) => 0.5 * (shifted_values[below - 1] + next),
        None => shifted_values[below - 1] * (1.0 + CLUSTER),
    };
    let tau = cut - sigma;
    let found = eigenvalues_below(stiffness, mass, tau);
    if found == below {
        Ok(())
    } else {
        Err(ModelError(format!(
            "Sturm sequence check failed: K - tau M has {found} negative pivots at tau = {tau:.6e} (omega = {:.6e} rad/s) \
             but the modal solution has {below} eigenvalues below it: a mode was missed",
            tau.max(0.0).sqrt()
        )))
    }
}

/// The number of eigenvalues of K phi = lambda M phi below tau: the negative pivots of K - tau M.
pub(crate) fn eigenvalues_below(stiffness: &SymBand, mass: &SymBand, tau: f64) -> usize {
    stiffness.combination(1.0, mass, -tau).ldlt().negative_pivots()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::{FeModel, FeOptions};

    fn free_free_beam(elements: u32) -> (SymBand, SymBand) {
        let toml = format!(
            "name = \"beam\"\norientation = \"horizontal\"\ngravity = 0\n[modal]\nmodes = 6\n\
             [materials.steel]\nE = 2.1e11\nnu = 0.3\nrho = 7800\n\
             [[section]]\nlength = 1.0\nouter_diameter = 0.05\nmaterial = \"steel\"\nelements = {elements}\n"
        );
        let fe = FeModel::build(&machine::Machine::from_toml(&toml).unwrap(), FeOptions::default()).unwrap();
        (fe.stiffness, fe.mass)
    }

    #[test]
    fn subspace_iteration_matches_the_dense_solver_on_a_free_rotor() {
        let (k, m) = free_free_beam(60);
        let (dense, dense_vectors) = generalized_eigen(k.to_dense().as_ref(), m.to_dense().as_ref()).unwrap();
        let (values, vectors) = lowest_eigenpairs(&k, &m, 10).unwrap();
        let scale = dense[9];
        for i in 0..10 {
            assert!((values[i] - dense[i]).abs() < 1e-12 * scale, "mode {i}: {} vs {}", values[i], dense[i]);
        }
        // Flexible modes are simple: the vectors agree up to sign (the rigid-body pair only as a plane).
        for i in 2..10 {
            let a = vectors.col(i);
            let b = dense_vectors.col(i);
            let sign = if (a.transpose() * b) < 0.0 { -1.0 } else { 1.0 };
            let diff = (0..a.nrows()).map(|r| (a[r] - sign * b[r]).abs()).fold(0.0, f64::max);
            assert!(diff < 1e-9 * b.norm_max(), "mode {i}: vectors differ by {diff:e}");
        }
    }

    #[test]
    fn sturm_check_accepts_a_complete_solution_and_detects_a_missed_mode() {
        let (k, m) = free_free_beam(40);
        let (dense, _) = generalized_eigen(k.to_dense().as_ref(), m.to_dense().as_ref()).unwrap();
        let sigma = spectral_shift(k.trace(), m.trace()).unwrap();
        let shifted: Vec<f64> = dense[..20].iter().map(|v| v + sigma).collect();
        assert_eq!(sturm_check(&k, &m, &shifted, sigma, 8), Ok(()));
        // A deliberately incomplete solve: its subspace lacks the third mode (the first flexible one),
        // so its 8 lowest Ritz values are modes 1, 2 and 4 to 9.
        let incomplete: Vec<f64> = shifted.iter().enumerate().filter(|&(i, _)| i != 2).map(|(_, &v)| v).collect();
        let err = sturm_check(&k, &m, &incomplete, sigma, 8).unwrap_err();
        assert!(err.0.contains("Sturm sequence check failed") && err.0.contains("9 negative pivots"), "{err}");
        // The rigid-body pair (a double eigenvalue at zero) is counted whole.
        assert_eq!(sturm_check(&k, &m, &shifted, sigma, 1), Ok(()));
        assert_eq!(eigenvalues_below(&k, &m, 0.5 * (dense[1] + dense[2])), 2);
    }
}
