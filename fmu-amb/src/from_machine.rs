//! The controller of a machine file: one radial bearing (channels y and z) per `[[radial_amb]]`, one
//! axial bearing per `[[axial_amb]]`, with the gains of `[controller]` and each magnet's constants.
//! For a vertical machine the axial channel carries its rotor's weight as a feed-forward.

use crate::config::{
    BearingAxes, BearingConfig, ChannelConfig, ChannelFaults, ConfigError, ControlMode, ControllerConfig, FeedForward,
    ForceLawGains, MagnetConstants, PidGains, Probe,
};
use machine::{Machine, Orientation};

/// The controller settings of a validated machine; an error if it has no `[controller]` section.
pub fn controller_config(m: &Machine) -> Result<ControllerConfig, ConfigError> {
    let ctrl = m.controller.as_ref().ok_or_else(|| ConfigError {
        field: "controller".into(),
        value: "missing".into(),
        allowed: "a [controller] section with T2, A_pr and B_dif".into(),
    })?;
    let mode = match ctrl.mode {
        machine::ControlMode::Pid => ControlMode::Pid,
        machine::ControlMode::ForceLaw => ControlMode::ForceLaw,
    };
    let radial_pid = PidGains { a_pr: ctrl.a_pr, b_dif: ctrl.b_dif, c_int: ctrl.c_int };
    let radial_law = ForceLawGains { k_d: ctrl.force_law_stiffness, d_d: ctrl.force_law_damping };
    let mut bearings: Vec<BearingConfig> = m
        .radial_ambs
        .iter()
        .map(|b| {
            let channel = channel(&b.magnet, radial_pid, radial_law, FeedForward::None);
            BearingConfig { name: b.name.clone(), t0: b.sampling_offset, axes: BearingAxes::Radial { y: channel.clone(), z: channel } }
        })
        .collect();
    let axial_pid = PidGains { a_pr: ctrl.axial_a_pr, b_dif: ctrl.axial_b_dif, c_int: ctrl.axial_c_int };
    let axial_law = ForceLawGains { k_d: ctrl.axial_force_law_stiffness, d_d: ctrl.axial_force_law_damping };
    for a in &m.axial_ambs {
        let feed_forward = match m.orientation {
            Orientation::Vertical if m.gravity > 0.0 => FeedForward::Weight { m0: m.rotor_mass(m.rotor_at(a.position)), g: m.gravity },
            _ => FeedForward::None,
        };
        let x = channel(&a.magnet, axial_pid, axial_law, feed_forward);
        bearings.push(BearingConfig { name: a.name.clone(), t0: a.sampling_offset, axes: BearingAxes::Axial { x } });
    }
    ControllerConfig::new(ctrl.sampling_period, mode, bearings)
}

fn channel(magnet: &machine::Magnet, pid: PidGains, force_law: ForceLawGains, feed_forward: FeedForward) -> ChannelConfig {
    ChannelConfig {
        pid,
        force_law,
        i0: magnet.i0,
        imax: magnet.i_max,
        magnet: MagnetConstants { g_m: magnet.g_m, l0: magnet.l0, s0: magnet.s0 },
        feed_forward,
        faults: ChannelFaults::default(),
        probe: Probe::OFF,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn test_stand_has_two_radial_and_one_axial_bearing() {
        let m = Machine::from_toml(include_str!("../../examples/test-stand.toml")).unwrap();
        let cfg = controller_config(&m).unwrap();
        assert_eq!(cfg.bearings().len(), 3);
        assert!((cfg.t2() - 100e-6).abs() < 1e-18);
        match &cfg.bearings()[2].axes {
            BearingAxes::Axial { x } => match x.feed_forward {
                // The weight of the whole 7.5 kg rotor.
                FeedForward::Weight { m0, g } => {
                    assert!((m0 - m.rotor_mass(0..m.sections.len())).abs() < 1e-12);
                    assert!((7.0..8.0).contains(&m0), "{m0}");
                    assert_eq!(g, 9.81);
                }
                other => panic!("{other:?}"),
            },
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn rsm_axial_bearings_carry_their_own_rotor() {
        let m = Machine::from_toml(include_str!("../../examples/rsm.toml")).unwrap();
        let cfg = controller_config(&m).unwrap();
        assert_eq!(cfg.bearings().len(), 6);
        let weights: Vec<f64> = cfg.bearings()[4..]
            .iter()
            .map(|b| match &b.axes {
                BearingAxes::Axial { x } => match x.feed_forward {
                    FeedForward::Weight { m0, .. } => m0,
                    _ => 0.0,
                },
                _ => 0.0,
            })
            .collect();
        let total = m.rotor_mass(0..m.sections.len());
        assert!((weights[0] + weights[1] - total).abs() < 1e-9 * total, "{weights:?} vs {total}");
        assert!(weights.iter().all(|&w| w > 400.0), "{weights:?}");
    }
}
