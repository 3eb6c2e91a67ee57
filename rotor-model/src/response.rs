//! Reading a computed response: the component of a sampled signal at one angular frequency (the
//! synchronous 1x of an imbalance response, or any harmonic), by least squares.

/// Amplitude A and phase (rad) of x(t) ~ A cos(w t + phase), by least squares on cos(w t) and
/// sin(w t) over the samples (t, x); the samples should span whole periods, or the fit also
/// absorbs part of any other component.
pub fn harmonic(t: &[f64], x: &[f64], w: f64) -> (f64, f64) {
    let (mut cc, mut ss, mut cs, mut xc, mut xs) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (&ti, &xi) in t.iter().zip(x) {
        let (s, c) = (w * ti).sin_cos();
        cc += c * c;
        ss += s * s;
        cs += c * s;
        xc += xi * c;
        xs += xi * s;
    }
    let det = cc * ss - cs * cs;
    let (a, b) = ((xc * ss - xs * cs) / det, (xs * cc - xc * cs) / det);
    // x = a cos(wt) + b sin(wt) = A cos(wt + phase).
    (a.hypot(b), (-b).atan2(a))
}

#[cfg(test)]
mod tests {
    use super::harmonic;

    #[test]
    fn recovers_amplitude_and_phase_beside_other_harmonics() {
        // 3 cos(5 t + 0.7) + 0.5 cos(10 t - 1) over three whole periods of the 5 rad/s component.
        let n = 3000;
        let period = std::f64::consts::TAU / 5.0;
        let t: Vec<f64> = (0..n).map(|k| 3.0 * period * k as f64 / n as f64).collect();
        let x: Vec<f64> = t.iter().map(|&t| 3.0 * (5.0 * t + 0.7).cos() + 0.5 * (10.0 * t - 1.0).cos()).collect();
        let (amplitude, phase) = harmonic(&t, &x, 5.0);
        assert!((amplitude - 3.0).abs() < 1e-12 && (phase - 0.7).abs() < 1e-12, "{amplitude} {phase}");
    }
}
