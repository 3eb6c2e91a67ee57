//! The exact flow of the gyroscopic coupling, v' = i (2 omega / m0) P v with v = a' + i b', over
//! the modes that a step integrates dynamically.
//!
//! The linear flow treats the modes too stiff for the step (omega h > [`QUASI_STATIC`], typically
//! the static deformation modes) quasi-statically: q follows the load and v = 0. A turn with the
//! whole of P would move velocity into them, which the flow then drops: energy lost at each step
//! (a free spinning test stand lost 17 % of its energy per second at 3600 rpm, 67 % at 1000
//! rad/s). The turn therefore uses P restricted to the dynamic modes, P_dd = Q diag(lambda) Q^T,
//! and leaves the quasi-static modes alone: the energy of the dynamic modes is conserved to
//! round-off whatever the speed. (The gyroscopic load on the quasi-static modes, 2 omega P_sd v_d,
//! would add to their static deflection only (omega omega_d / omega_s^2 of it, 1e-4 on the test
//! stand), and is left out.)
//!
//! Which modes are dynamic depends on the step length, which contact refinement shortens: the
//! decomposition is kept for every count of dynamic modes a step up to the longest one can have
//! (the modes in order of frequency), built once per instance.

use super::linear_flow::QUASI_STATIC;
use super::Square;

/// The turn over the first `dynamic` modes in order of frequency: P_dd's eigenvectors embedded in
/// the first `span` modes. When the dynamic modes are the first ones (as in a modal basis ordered
/// by frequency) the span is theirs and the quasi-static modes after them are left out; else it is
/// all K modes, the quasi-static ones as unit vectors with lambda = 0, which do not turn.
#[derive(Clone, Debug)]
pub struct Turn {
    /// The modes the turn acts on: the first `span`.
    pub span: usize,
    /// Q (span x span): row i, column j is mode i's share of component j.
    pub vectors: Square,
    /// Q^T, so that Q x too runs along rows.
    pub vectors_t: Square,
    pub values: Vec<f64>,
}

/// Every turn a step can need, by its number of dynamic modes.
#[derive(Clone, Debug)]
pub struct GyroscopicTurns {
    omega: Vec<f64>,
    /// The fewest dynamic modes of a step (that of the longest step), the index of `turns[0]`.
    fewest: usize,
    turns: Vec<Turn>,
}

impl GyroscopicTurns {
    /// The turns of the gyroscopic matrix P (K x K) with modal frequencies `omega`, for steps up to
    /// `longest_step`.
    pub fn new(p: &faer::Mat<f64>, omega: &[f64], longest_step: f64) -> GyroscopicTurns {
        let k = omega.len();
        let mut order: Vec<usize> = (0..k).collect();
        order.sort_by(|&i, &j| omega[i].total_cmp(&omega[j]));
        let fewest = dynamic_count(omega, longest_step);
        let turns = (fewest..=k).map(|d| restricted_turn(p, &order, d)).collect();
        GyroscopicTurns { omega: omega.to_vec(), fewest, turns }
    }

    /// The number of modes a step of length h integrates dynamically.
    pub fn dynamic_modes(&self, h: f64) -> usize {
        dynamic_count(&self.omega, h).max(self.fewest)
    }

    /// The turn over `dynamic` modes (as [`GyroscopicTurns::dynamic_modes`] gives).
    pub fn turn(&self, dynamic: usize) -> &Turn {
        &self.turns[dynamic.clamp(self.fewest, self.omega.len()) - self.fewest]
    }
}

/// Modes with omega h within [`QUASI_STATIC`] (the linear flow's test for its nominal components).
fn dynamic_count(omega: &[f64], h: f64) -> usize {
    omega.iter().filter(|&&w| !(w > 0.0 && w * h > QUASI_STATIC)).count()
}

/// P restricted to the `d` lowest modes of `order`, decomposed and embedded in the span of
/// [`Turn`].
fn restricted_turn(p: &faer::Mat<f64>, order: &[usize], d: usize) -> Turn {
    let k = order.len();
    let dynamic = &order[..d];
    let span = if dynamic.iter().all(|&i| i < d) { d } else { k };
    let block = faer::Mat::from_fn(d, d, |r, c| 0.5 * (p[(dynamic[r], dynamic[c])] + p[(dynamic[c], dynamic[r])]));
    let mut vectors = Square::zeros(span);
    let mut values = vec![0.0; span];
    if d > 0 {
        let eig = block.self_adjoint_eigen(faer::Side::Lower).expect("the eigen-decomposition of a small symmetric matrix converges");
        for j in 0..d {
            values[j] = eig.S()[j];
            for (r, &i) in dynamic.iter().enumerate() {
                vectors.data[i * span + j] = eig.U()[(r, j)];
            }
        }
    }
    for (j, &i) in order.iter().enumerate().skip(d).filter(|&(_, &i)| i < span) {
        vectors.data[i * span + j] = 1.0;
    }
    let vectors_t = vectors.transposed();
    Turn { span, vectors, vectors_t, values }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_restricted_turn_decomposes_the_dynamic_block_and_leaves_the_rest() {
        // Three modes; the stiffest (index 1) is quasi-static for h = 1e-3.
        let p = faer::Mat::from_fn(3, 3, |i, j| [[2.0, 0.5, 0.3], [0.5, 1.0, 0.2], [0.3, 0.2, 4.0]][i][j]);
        let omega = [10.0, 1e4, 100.0];
        let turns = GyroscopicTurns::new(&p, &omega, 1e-3);
        assert_eq!(turns.dynamic_modes(1e-3), 2);
        assert_eq!(turns.dynamic_modes(1e-5), 3);
        let t = turns.turn(2);
        assert_eq!(t.span, 3, "the dynamic modes are not the first ones");
        // Q diag(lambda) Q^T is P on the dynamic modes (0 and 2) and zero elsewhere; Q orthogonal.
        let dynamic = [0usize, 2];
        for i in 0..3 {
            for j in 0..3 {
                let pd: f64 = (0..3).map(|c| t.vectors.data[i * 3 + c] * t.values[c] * t.vectors.data[j * 3 + c]).sum();
                let expected = if dynamic.contains(&i) && dynamic.contains(&j) { p[(i, j)] } else { 0.0 };
                assert!((pd - expected).abs() < 1e-12, "P_dd ({i}, {j}): {pd} vs {expected}");
                let qqt: f64 = (0..3).map(|c| t.vectors.data[i * 3 + c] * t.vectors.data[j * 3 + c]).sum();
                assert!((qqt - f64::from(u8::from(i == j))).abs() < 1e-12, "Q Q^T ({i}, {j})");
            }
        }
    }

    #[test]
    fn dynamic_modes_first_in_order_give_a_turn_over_them_alone() {
        // Modes in order of frequency; the last is quasi-static for h = 1e-3.
        let p = faer::Mat::from_fn(3, 3, |i, j| [[2.0, 0.3, 0.5], [0.3, 4.0, 0.2], [0.5, 0.2, 1.0]][i][j]);
        let turns = GyroscopicTurns::new(&p, &[10.0, 100.0, 1e4], 1e-3);
        let t = turns.turn(2);
        assert_eq!((t.span, t.values.len(), t.vectors.n), (2, 2, 2));
        for i in 0..2 {
            for j in 0..2 {
                let pd: f64 = (0..2).map(|c| t.vectors.data[i * 2 + c] * t.values[c] * t.vectors.data[j * 2 + c]).sum();
                assert!((pd - p[(i, j)]).abs() < 1e-12, "P_dd ({i}, {j}): {pd}");
                let qqt: f64 = (0..2).map(|c| t.vectors.data[i * 2 + c] * t.vectors.data[j * 2 + c]).sum();
                assert!((qqt - f64::from(u8::from(i == j))).abs() < 1e-12, "Q Q^T ({i}, {j})");
            }
        }
        assert_eq!(turns.turn(3).span, 3);
    }
}
