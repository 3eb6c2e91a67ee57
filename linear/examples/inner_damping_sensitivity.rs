//! How much the sensitivity peak of the RSM (first axis, every t0 = 0 as the stepped-sine test
//! takes it) depends on where the inner damping is linearised: every basis mode at its own basis
//! frequency (what `analyze` does), or every basis mode at the forcing frequency w (in the
//! rotating frame |w - omega| for a forward part, w + omega for a backward one: both shown), one
//! loop per frequency. `cargo run --release -p linear-analysis --example inner_damping_sensitivity`
use linear_analysis::machine::{MachineModel, Options, SettingValue};
use linear_analysis::response::{sensitivities, Resolvent};

fn main() {
    let settings: Vec<(String, SettingValue)> = ["AMB1", "AMB2", "AMB3", "AMB4"].iter().map(|b| (format!("{b}.t0"), SettingValue::Real(0.0))).collect();
    let m = MachineModel::new(include_bytes!("../../examples/rsm.toml"), &settings, Options::default()).unwrap();
    let k = m.plant.modes;
    for rpm in [0.0, 3600.0] {
        let omega = rpm * std::f64::consts::PI / 30.0;
        let f: Vec<f64> = (0..41).map(|i| 12.0 + 0.1 * i as f64).collect();
        let base = {
            let lp = m.sampled_loop(omega);
            let map = lp.period_map(&lp.gains());
            sensitivities(&lp, &map, &Resolvent::new(&map.m), &f).remove(0)
        };
        let at = |rot: &dyn Fn(f64) -> f64| -> Vec<f64> {
            f.iter().map(|&fr| {
                let w = 2.0 * std::f64::consts::PI * fr;
                let lp = m.sampled_loop_at(omega, Some(&vec![rot(w).max(1e-3); k]));
                let map = lp.period_map(&lp.gains());
                sensitivities(&lp, &map, &Resolvent::new(&map.m), &[fr]).remove(0)[0].norm()
            }).collect()
        };
        let fw = at(&|w| w);
        let fwd = at(&|w| (w - omega).abs());
        let bwd = at(&|w| w + omega);
        let pk = |g: &[f64]| g.iter().cloned().enumerate().fold((0, 0.0), |b, (i, x)| if x > b.1 { (i, x) } else { b });
        let (i0, g0) = pk(&base.iter().map(|g| g.norm()).collect::<Vec<_>>());
        let (i1, g1) = pk(&fw);
        let (i2, g2) = pk(&fwd);
        let (i3, g3) = pk(&bwd);
        println!("{rpm} rpm AMB1.y peak: basis-frequency {:.3} dB at {:.1} Hz | all modes at w {:.3} dB at {:.1} | at |w-Omega| {:.3} dB at {:.1} | at w+Omega {:.3} dB at {:.1}",
            20.0 * g0.log10(), f[i0], 20.0 * g1.log10(), f[i1], 20.0 * g2.log10(), f[i2], 20.0 * g3.log10(), f[i3]);
    }
}
