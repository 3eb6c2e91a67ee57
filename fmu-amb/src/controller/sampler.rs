//! Sample instants t_k = t0 + k T2 (paper (18)) and which communication step processes them.
//!
//! Every instant t_k carries two events, in this order:
//! 1. **update** U_k: the output for t_k < t < t_{k+1} is computed from the samples taken before
//!    t_k (the paper's one-sample computation delay: it uses Y_{k-1}, Y_{k-2}, ...);
//! 2. **sample** S_k: the input is read, Y_k = Y_s(t_k).
//!
//! A communication step `do_step(t, h)` processes
//! - the updates U_k with t < t_k <= t + h: the outputs read at the communication point t + h = t_k
//!   are the ones valid just after t_k (what a rotor stepping from t + h must see);
//! - the samples S_k with t <= t_k < t + h: a sample at t_k = t uses the input set by the master at
//!   that communication point, which is Y_s(t_k) exactly. A sample strictly inside the step uses the
//!   input held over the step (zero-order hold of the value set at t): *inexact*, reported once.
//!
//! So a communication step that divides T2 and t0 loses nothing. Because U_k needs only samples
//! before t_k, the two half-open rules never conflict: events are processed in time order
//! U_0, S_0, U_1, S_1, ...
//!
//! Instants are compared with a tolerance `tol = 1e-6 T2` ([`TIME_TOL_REL`]): an instant within
//! `tol` of a communication point is taken to be at that point (master times are sums of steps and
//! carry rounding). The same tolerance defines "at or after" for fault times: a fault at `t_f`
//! acts from the first instant `t_k >= t_f - tol`.

/// Relative time tolerance (times T2) used to match instants with communication points.
pub const TIME_TOL_REL: f64 = 1e-6;

/// The latest time |t| (s) at which a clock of period `t2` still resolves its instants within
/// the tolerance `TIME_TOL_REL * t2` ([`fmi_slave::latest_resolved_time`]: 4.5e5 s for T2 =
/// 100 us); a start time or a step end beyond it is refused.
pub fn latest_time(t2: f64) -> f64 {
    fmi_slave::latest_resolved_time(t2)
}

/// Fixed sampling clock of one bearing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampler {
    /// t0, the offset (s).
    pub t0: f64,
    /// T2, the period (s).
    pub t2: f64,
    /// Tolerance (s), `TIME_TOL_REL * T2`.
    pub tol: f64,
}

/// Where the clock stands: the index of the next update and of the next sample. Either
/// `next_update == next_sample` (next event: U_{next_update}) or `next_update == next_sample + 1`
/// (next event: S_{next_sample}).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct SamplerState {
    pub next_update: u64,
    pub next_sample: u64,
}

/// One event of the clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event {
    /// U_k at t_k.
    Update { k: u64, t_k: f64 },
    /// S_k at t_k; `exact` when t_k coincides with the communication point at the step start.
    Sample { k: u64, t_k: f64, exact: bool },
}

impl Sampler {
    pub fn new(t0: f64, t2: f64) -> Self {
        Sampler { t0, t2, tol: TIME_TOL_REL * t2 }
    }

    /// t_k = t0 + k T2.
    #[inline]
    pub fn instant(&self, k: u64) -> f64 {
        self.t0 + (k as f64) * self.t2
    }

    /// True when the instant `t_k` is at or after the time `t` (with the tolerance).
    #[inline]
    pub fn at_or_after(&self, t_k: f64, t: f64) -> bool {
        t_k >= t - self.tol
    }

    /// The clock at the start time: updates at instants <= t_start are taken as done (the initial
    /// outputs stand for them); the first sample is the first instant >= t_start. Bounded work
    /// for any `t_start`: the estimate from one division is corrected by at most two instants
    /// either way, which is exact for |t_start| up to [`latest_time`].
    pub fn start(&self, t_start: f64) -> SamplerState {
        // First k with t_k >= t_start - tol (k >= 0); the float-to-integer cast saturates.
        let mut k = if t_start - self.tol <= self.t0 {
            0
        } else {
            ((t_start - self.t0) / self.t2).floor().max(0.0) as u64
        };
        for _ in 0..2 {
            if k > 0 && self.instant(k - 1) >= t_start - self.tol {
                k -= 1;
            }
        }
        for _ in 0..2 {
            if self.instant(k) < t_start - self.tol {
                k = k.saturating_add(1);
            }
        }
        let next_update = if self.instant(k) <= t_start + self.tol { k.saturating_add(1) } else { k };
        SamplerState { next_update, next_sample: k }
    }

    /// The next event of the step from `t` to `t_end`, advancing the state, or `None` when the
    /// remaining events belong to later steps.
    #[inline]
    pub fn next_event(&self, st: &mut SamplerState, t: f64, t_end: f64) -> Option<Event> {
        if st.next_update == st.next_sample {
            let k = st.next_update;
            let t_k = self.instant(k);
            if t_k <= t_end + self.tol {
                st.next_update += 1;
                Some(Event::Update { k, t_k })
            } else {
                None
            }
        } else {
            let k = st.next_sample;
            let t_k = self.instant(k);
            let at_start = t_k <= t + self.tol;
            if at_start || t_k < t_end - self.tol {
                st.next_sample += 1;
                let exact = at_start && t_k >= t - self.tol;
                Some(Event::Sample { k, t_k, exact })
            } else {
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn events(s: &Sampler, st: &mut SamplerState, t: f64, h: f64) -> Vec<Event> {
        let mut v = Vec::new();
        while let Some(e) = s.next_event(st, t, t + h) {
            v.push(e);
        }
        v
    }

    #[test]
    fn step_equal_to_t2_updates_at_the_end_and_samples_at_the_start() {
        let s = Sampler::new(0.0, 1e-4);
        let mut st = s.start(0.0);
        assert_eq!(st, SamplerState { next_update: 1, next_sample: 0 });
        let e = events(&s, &mut st, 0.0, 1e-4);
        assert_eq!(e, vec![Event::Sample { k: 0, t_k: 0.0, exact: true }, Event::Update { k: 1, t_k: 1e-4 }]);
        let e = events(&s, &mut st, 1e-4, 1e-4);
        assert_eq!(e, vec![Event::Sample { k: 1, t_k: 1e-4, exact: true }, Event::Update { k: 2, t_k: 2e-4 }]);
    }

    #[test]
    fn offset_and_inexact_samples() {
        // t0 = 0.25 T2 with step T2: the sample at t0 is strictly inside the first step.
        let s = Sampler::new(0.25e-4, 1e-4);
        let mut st = s.start(0.0);
        assert_eq!(st, SamplerState { next_update: 0, next_sample: 0 });
        let e = events(&s, &mut st, 0.0, 1e-4);
        assert_eq!(
            e,
            vec![Event::Update { k: 0, t_k: 0.25e-4 }, Event::Sample { k: 0, t_k: 0.25e-4, exact: false }]
        );
    }

    #[test]
    fn the_clock_starts_in_bounded_time_at_any_start_time() {
        let s = Sampler::new(0.0, 1e-4);
        let latest = latest_time(1e-4);
        assert!((latest - 1e-10 / f64::EPSILON).abs() < 1e-6 * latest, "4.5e5 s for T2 = 100 us: {latest}");
        let k = (latest / 1e-4).floor();
        let at_latest = s.start(k * 1e-4);
        assert!((at_latest.next_sample as f64 - k).abs() <= 1.0, "{at_latest:?} near instant {k}");
        for t in [2e15, 1e300, f64::MAX, f64::INFINITY, -1e300] {
            let st = s.start(t);
            assert!(st.next_update <= st.next_sample.saturating_add(1), "{t}: {st:?}");
        }
    }

    #[test]
    fn start_inside_the_clock() {
        let s = Sampler::new(0.0, 1e-4);
        // Start between t_2 and t_3: first sample is S_3, preceded by U_3.
        assert_eq!(s.start(2.5e-4), SamplerState { next_update: 3, next_sample: 3 });
        // Start at t_2 (up to rounding): U_2 counts as done.
        assert_eq!(s.start(2.0e-4 + 1e-13), SamplerState { next_update: 3, next_sample: 2 });
    }
}
