//! Builders shared by the integration tests (plain values only).
#![allow(dead_code)]

use fmu_amb::*;

pub fn channel(i0: f64, imax: f64, pid: PidGains) -> ChannelConfig {
    ChannelConfig {
        pid,
        force_law: ForceLawGains::ZERO,
        i0,
        imax,
        magnet: MagnetConstants { g_m: 1.0, l0: 0.05, s0: 3.0e-4 },
        feed_forward: FeedForward::None,
        faults: ChannelFaults::default(),
        probe: Probe::OFF,
    }
}

/// One axial bearing "ax" with one channel: a single-channel controller.
pub fn single(t2: f64, t0: f64, mode: ControlMode, ch: ChannelConfig) -> ControllerConfig {
    ControllerConfig::new(t2, mode, vec![BearingConfig { name: "ax".into(), t0, axes: BearingAxes::Axial { x: ch } }])
        .expect("valid config")
}

/// A deterministic, non-trivial displacement signal (m): two tones and an offset, amplitude large
/// enough to saturate gains of ~1e4 A/m.
pub fn signal(t: f64) -> f64 {
    1.2e-4 * (2.0 * std::f64::consts::PI * 170.0 * t).sin()
        + 0.6e-4 * (2.0 * std::f64::consts::PI * 1130.0 * t + 0.3).sin()
        + 0.3e-4
}

pub fn excitation_signal(t: f64) -> f64 {
    0.05 * (2.0 * std::f64::consts::PI * 600.0 * t).cos()
}
