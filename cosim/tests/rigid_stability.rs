//! The rigid-rotor stability boundary of the paper's Figure 4, verified: a short, stiff rotor on
//! one radial AMB at its centre of mass is, in y, a rigid mass on one linearised magnet pair
//! (negative stiffness ks, current gain ki), with the sensor lag T1, the controller's sampling T2,
//! zero-order hold and one-sample delay. The analytic boundary (the exact discrete closed loop of
//! `fmu_amb::analysis`) must agree within 2% with the one found by co-simulating the two models.
//!
//! The current loop: the machine has no switching amplifier, and the averaged one is given a
//! bandwidth of 1e7 rad/s (a lag of 0.1 us against T2 = 100 us), so the coil current follows the
//! command; the analytic model has no current loop.

use cosim::Coupled;
use fmi_slave::CoSimModel;
use fmu_amb::analysis::{apr_stability_interval, RigidAxis};

const T2: f64 = 1e-4;

/// The rotor's internal step. At B_dif = 1 A s/m the upper edge is set by a phase margin of about
/// 0.005 rad at the loop's 300 rad/s, so even the integrator's second-order phase error,
/// (omega h)^2 ~ 2e-4 rad at a step of 50 us (the default is 100 us), moves that edge by about 4%; at 10 us it
/// is within 2% (and it converges to the analytic edge as the step shrinks).
const T1: f64 = 2e-5;
const MAX_STEP: f64 = 1e-5;

fn machine() -> String {
    format!(
        r#"
name = "rigid"
orientation = "horizontal"
gravity = 0
[modal]
modes = 2
[materials.steel]
E = 2.1e11
nu = 0.3
rho = 7850
[[section]]
length = 0.1
outer_diameter = 0.1
material = "steel"
elements = 4
[[radial_amb]]
name = "A"
position = 0.05
support_stiffness = 1e5
magnet = {{ L0 = 0.02, S = 0.4e-3, S0 = 0.4e-3, R = 2.0, I0 = 1.0, Imax = 3.0 }}
[[sensor]]
name = "sA"
position = 0.05
bearing = "A"
T1 = {T1}
[[retainer]]
name = "rA"
position = 0.05
rotor_radius = 0.05
bore_radius = 0.0502
contact_stiffness = 1e8
friction = 0.0
[controller]
T2 = {T2}
A_pr = 3000
B_dif = 3
"#
    )
}

/// The rigid axis of that machine: its mass and the magnet pair's ks and ki.
fn axis() -> RigidAxis {
    let m = 7850.0 * std::f64::consts::PI / 4.0 * 0.1 * 0.1 * 0.1;
    let c = 0.02 * 0.4e-3 / 2.0;
    RigidAxis { m, ks: 4.0 * c / 0.4e-3f64.powi(3), ki: 4.0 * c / 0.4e-3f64.powi(2), t1: T1 }
}

/// Co-simulates 0.6 s from a 2 um offset and classifies: stable when the displacement envelope of
/// the last 0.2 s is below that of the first 0.2 s (the transient decays) and the retainer was
/// never touched.
fn cosimulated_stable(a_pr: f64, b_dif: f64) -> bool {
    let mut c = Coupled::new(&machine()).unwrap();
    c.rotor.set("amplifier.bandwidth", 1e7).unwrap();
    c.rotor.set("integrator.max_step", MAX_STEP).unwrap();
    c.rotor.set("imbalance.scale", 0.0).unwrap();
    c.initialize().unwrap();
    for axis in ["y", "z"] {
        c.amb.set_real(vr(&c, &format!("A.{axis}.A_pr")), a_pr).unwrap();
        c.amb.set_real(vr(&c, &format!("A.{axis}.B_dif")), b_dif).unwrap();
    }
    // Displace the translation mode (the tilt mode, free here, does not reach the bearing).
    let row = c.rotor.plant().radial[0].row.clone();
    let translation = (0..row.len()).max_by(|&i, &j| row[i].abs().total_cmp(&row[j].abs())).unwrap();
    c.rotor.plant_state_mut().a[translation] = 2e-6 / row[translation];
    c.rotor.refresh_outputs();
    let steps = (0.6 / T2).round() as usize;
    let (mut early, mut late) = (0.0f64, 0.0f64);
    for i in 0..steps {
        if c.step(T2).is_err() {
            return false;
        }
        let y = c.rotor.get("A.y.displacement").unwrap().abs();
        if c.rotor.get_boolean_by_name("rA.contact") {
            return false;
        }
        if i < steps / 3 {
            early = early.max(y);
        } else if i >= 2 * steps / 3 {
            late = late.max(y);
        }
    }
    late < early
}

fn vr(c: &Coupled, name: &str) -> u32 {
    c.amb.description().variables.iter().find(|v| v.name == name).map(|v| v.value_reference).unwrap()
}

/// Bisection of the co-simulated boundary between a stable and an unstable A_pr.
fn boundary(b_dif: f64, mut stable: f64, mut unstable: f64) -> f64 {
    assert!(cosimulated_stable(stable, b_dif), "A_pr = {stable} must be stable");
    assert!(!cosimulated_stable(unstable, b_dif), "A_pr = {unstable} must be unstable");
    for _ in 0..10 {
        let mid = 0.5 * (stable + unstable);
        if cosimulated_stable(mid, b_dif) {
            stable = mid;
        } else {
            unstable = mid;
        }
    }
    0.5 * (stable + unstable)
}

#[test]
fn cosimulated_stability_boundary_matches_the_z_domain_analysis() {
    let p = axis();
    for b_dif in [1.0, 3.0, 6.0] {
        let analytic = apr_stability_interval(&p, T2, b_dif, 0.0, (100.0, 1e6), 400).expect("a stable interval");
        let middle = (analytic.a_min * analytic.a_max).sqrt();
        let lower = boundary(b_dif, middle, 0.5 * analytic.a_min);
        assert!((lower - analytic.a_min).abs() < 0.02 * analytic.a_min, "B_dif {b_dif}: lower edge {lower} vs {}", analytic.a_min);
        let upper = boundary(b_dif, middle, 2.0 * analytic.a_max);
        assert!((upper - analytic.a_max).abs() < 0.02 * analytic.a_max, "B_dif {b_dif}: upper edge {upper} vs {}", analytic.a_max);
    }
}


