//! The rotor's structural faults through the rotor FMU against closed forms independent of the
//! finite-element and modal models: the breathing crack's static deflection (open, closed, half
//! open, and at 60 degrees with both of the crack's directions) on a beam on two springs by the
//! unit-load method with the hinge's c M m; the 1x bearing forces of a misaligned connection
//! against its spring's offset force on two beams; faults injected into a running instance (and
//! carried by its saved state) against the same faults planned with their onset; the 2x peak of a
//! cracked rotor's run-up at half the first critical speed of the FE Campbell diagram (and at the
//! damped FE model's 2x response peak), with 1x and 3x beside it.

mod common;

use common::{fmu, run};
use std::f64::consts::PI;

const E: f64 = 2.1e11;
const NU: f64 = 0.3;
const DIAMETER: f64 = 0.04;
/// The bearings' stiffness in the static tests (N/m).
const STIFFNESS: f64 = 1e7;

fn magnet_and_sensor(name: &str, x: f64, stiffness: f64) -> String {
    format!(
        r#"
[[radial_amb]]
name = "{name}"
position = {x}
support_stiffness = {stiffness}
magnet = {{ L0 = 0.02, S = 0.4e-3, S0 = 0.4e-3, R = 2.0, I0 = 1.0, Imax = 3.0 }}
[[sensor]]
name = "s{name}"
position = {x}
bearing = "{name}"
"#
    )
}

/// A solid 0.8 m, 40 mm steel shaft of 16 elements on two bearings at 0.1 and 0.7 m, with a load
/// point and a probe (a retainer far from contact) at `probe` m.
fn cracked_shaft(gravity: f64, stiffness: f64, probe: f64, static_loads: &str) -> String {
    format!(
        r#"
name = "cracked"
orientation = "horizontal"
gravity = {gravity}
[modal]
modes = 6
static_modes = true
static_loads = [{static_loads}]
[materials.steel]
E = {E}
nu = {NU}
rho = 7850
[[section]]
length = 0.8
outer_diameter = {DIAMETER}
material = "steel"
elements = 16
{a}{b}
[[retainer]]
name = "probe"
position = {probe}
rotor_radius = 0.02
bore_radius = 0.03
contact_stiffness = 2e7
friction = 0.0
[[load]]
name = "P"
position = {probe}
"#,
        a = magnet_and_sensor("A", 0.1, stiffness),
        b = magnet_and_sensor("B", 0.7, stiffness),
    )
}

/// The section's bending stiffness E I and shear stiffness r* G f (Cowper's r* of a solid circle).
fn section_stiffness() -> (f64, f64) {
    let r = DIAMETER / 2.0;
    let (area, inertia) = (PI * r * r, PI * r.powi(4) / 4.0);
    let g = E / (2.0 * (1.0 + NU));
    let shear_coefficient = 6.0 * (1.0 + NU) / (7.0 + 6.0 * NU);
    (E * inertia, shear_coefficient * g * area)
}

/// A beam on two springs (x_A, k_A), (x_B, k_B): its support forces, internal forces and
/// flexibilities under a unit load ([`Unit`]), by statics and the unit-load method.
struct TwoSupportBeam {
    supports: [(f64, f64); 2],
}

/// Papadopoulos' compliances [c_55, c_44] of a crack of depth ratio `depth` in the test shaft.
fn crack_compliance(depth: f64) -> [f64; 2] {
    let scale = (1.0 - NU * NU) / (E * (DIAMETER / 2.0).powi(3));
    rotor_model::crack::dimensionless_compliance(depth).map(|c| c * scale)
}

/// The probe's static deflection (y, z) under 100 N along +y at the probe with the crack at
/// `crack_x`, depth `depth` and direction `angle` (the rotor at rest at phi = 0), run to rest on
/// damped linear bearings.
fn static_deflection(toml: &str, crack_x: f64, depth: f64, angle: f64, switching: bool) -> [f64; 2] {
    let mut f = fmu(toml);
    common::linear_bearings(&mut f, STIFFNESS, 3e3);
    f.set_flag("spin.prescribed", true).unwrap();
    f.set("crack.x", crack_x).unwrap();
    f.set("crack.depth", depth).unwrap();
    f.set("crack.angle", angle).unwrap();
    f.set_flag("crack.switching", switching).unwrap();
    f.initialize().unwrap();
    // The load rises slowly (over 0.5 s, 100 times the slowest mode's period) and holds, so that
    // it leaves no transient to settle.
    let t = run(&mut f, 0.0, 0.5, 1e-3, |t, f| f.set("P.force_y", 100.0 * t / 0.5).unwrap());
    run(&mut f, t, 0.2, 1e-3, |_, _| {});
    [f.get("probe.y").unwrap(), f.get("probe.z").unwrap()]
}

/// The static deflections' tolerance relative to the healthy one: the slowly loaded rotor settles
/// to within a few 1e-6 of its static deflection (the healthy run meets the closed form to 3e-6),
/// and the static modes make the Ritz solution of the hinge model exact; the open crack's share is
/// 1.7 % of the deflection, so this is 0.06 % of it.
const TOLERANCE: f64 = 1e-5;

#[test]
fn the_cracked_shafts_static_deflection_is_the_hinge_models() {
    let (probe, crack_x, depth, force) = (0.35, 0.47, 0.2, 100.0);
    let beam = TwoSupportBeam { supports: [(0.1, STIFFNESS), (0.7, STIFFNESS)] };
    let healthy = force * beam.influence((0.0, 0.8), Unit::Force(probe), Unit::Force(probe));
    let [c55, c44] = crack_compliance(depth);
    // The moment at the crack per unit load, and the crack frame's compliances with the
    // Mayes-Davies opening f = (1 + cos gamma) / 2: a +y load bends the +y side into tension, so
    // the crack along +y (angle 0) opens fully. The hinge's rotation jump C m in the crack frame
    // gives the deflection (M_c^2 / P) (cos^2 c_xi + sin^2 c_eta, sin cos (c_xi - c_eta)).
    let m = beam.internal(Unit::Force(probe), crack_x).0;
    let toml = cracked_shaft(0.0, STIFFNESS, probe, "\"crack\", \"loads\"");
    for (angle, f) in [(0.0, 1.0), (PI, 0.0), (0.5 * PI, 0.5), (PI / 3.0, 0.75)] {
        let (c_xi, c_eta) = (f * c55, f * c44);
        let (sin, cos) = f64::sin_cos(angle);
        let expected = [
            healthy + force * m * m * (cos * cos * c_xi + sin * sin * c_eta),
            force * m * m * sin * cos * (c_xi - c_eta),
        ];
        let got = static_deflection(&toml, crack_x, depth, angle, false);
        println!("crack angle {angle:.4}: deflection {got:?}, closed form {expected:?} (healthy {healthy:e})");
        assert!((got[0] - expected[0]).abs() < TOLERANCE * healthy, "y at angle {angle}: {} vs {}", got[0], expected[0]);
        assert!((got[1] - expected[1]).abs() < TOLERANCE * healthy, "z at angle {angle}: {} vs {}", got[1], expected[1]);
    }
    // The switching crack opens under the same load.
    let open = static_deflection(&toml, crack_x, depth, 0.0, true);
    let expected = healthy + force * m * m * c55;
    assert!((open[0] - expected).abs() < TOLERANCE * healthy, "switching crack open: {} vs {expected}", open[0]);
    // Without the crack's static mode the eigenmodes miss the hinge's kink: the Ritz deflection is
    // smaller than the hinge model's (the basis is stiffer), yet more than the healthy one.
    let without = static_deflection(&cracked_shaft(0.0, STIFFNESS, probe, "\"loads\""), crack_x, depth, 0.0, false);
    println!("open crack without its static mode: {} (hinge model {expected}, healthy {healthy})", without[0]);
    assert!(without[0] < expected - 1e-3 * (expected - healthy) && without[0] > healthy, "{} vs {expected}", without[0]);
}


/// Two 0.5 m halves of the 40 mm shaft, each on two bearings (A, B at 0.1, 0.4; C, D at 0.65, 0.95),
/// joined at 0.5 m by the elastic connection "coupling" (k_t, and a rotational stiffness of
/// 1e-3 N m/rad: a hinge), with its static modes.
fn coupled_halves(k_t: f64) -> String {
    let bearings: String = [("A", 0.1), ("B", 0.4), ("C", 0.65), ("D", 0.95)].iter().map(|(n, x)| magnet_and_sensor(n, *x, STIFFNESS)).collect();
    format!(
        r#"
name = "coupled"
orientation = "horizontal"
gravity = 0
[modal]
modes = 8
static_modes = true
static_loads = ["connections"]
[materials.steel]
E = {E}
nu = {NU}
rho = 7850
[[section]]
name = "left"
length = 0.5
outer_diameter = {DIAMETER}
material = "steel"
elements = 10
[[section]]
name = "right"
length = 0.5
outer_diameter = {DIAMETER}
material = "steel"
elements = 10
[[connection]]
after = "left"
name = "coupling"
kind = "elastic"
translational_stiffness = {k_t}
rotational_stiffness = 1e-3
{bearings}
"#
    )
}

/// The amplitude at `order` x of each named output over the last whole revolution of a slow
/// prescribed spin (5 rad/s, far below the first mode: the response is quasi-static to
/// (10 / 2000)^2).
fn slow_spin_amplitudes(f: &mut fmu_rotor::RotorFmu, names: &[&str], order: f64) -> Vec<f64> {
    let speed = 5.0;
    f.set_flag("spin.prescribed", true).unwrap();
    f.set("spin.initial_speed", speed).unwrap();
    f.set("drive.speed", speed).unwrap();
    f.initialize().unwrap();
    let h = 1e-3;
    let t = run(f, 0.0, 0.5, h, |_, _| {});
    let revolution = 2.0 * PI / speed;
    let (mut angle, mut values) = (Vec::new(), vec![Vec::new(); names.len()]);
    run(f, t, (revolution / h).round() * h, h, |_, f| {
        angle.push(f.get("spin.angle").unwrap());
        for (v, n) in values.iter_mut().zip(names) {
            v.push(f.get(n).unwrap());
        }
    });
    // Without the mean (the static part), which over a revolution of samples not quite uniform in
    // the angle would leak into the fit.
    values
        .iter()
        .map(|v| {
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let x: Vec<f64> = v.iter().map(|x| x - mean).collect();
            common::harmonic(&angle, &x, order).0
        })
        .collect()
}

#[test]
fn a_connections_runout_loads_the_bearings_at_1x_as_its_springs_closed_form() {
    let (k_t, offset) = (2e6, 50e-6);
    let mut f = fmu(&coupled_halves(k_t));
    for b in ["A", "B", "C", "D"] {
        f.set_flag(&format!("{b}.linear"), true).unwrap();
        f.set(&format!("{b}.d_linear"), 3e3).unwrap();
    }
    f.set("coupling.misalignment.runout", offset).unwrap();
    let got = slow_spin_amplitudes(&mut f, &["A.y.force", "A.z.force", "B.y.force", "D.z.force"], 1.0);
    // The runout in the connection's spring, k_t (du + e), against each half's flexibility at
    // its face (unit-load method): the force F = k_t e / (1 + k_t (f_L + f_R)) on the faces,
    // carried by each half's bearings as a beam on two supports with an overhang to the face.
    let left = TwoSupportBeam { supports: [(0.1, STIFFNESS), (0.4, STIFFNESS)] };
    let right = TwoSupportBeam { supports: [(0.65, STIFFNESS), (0.95, STIFFNESS)] };
    let flexibility = left.influence((0.0, 0.5), Unit::Force(0.5), Unit::Force(0.5)) + right.influence((0.5, 1.0), Unit::Force(0.5), Unit::Force(0.5));
    let force = k_t * offset / (1.0 + k_t * flexibility);
    let [a, b] = left.support_forces(Unit::Force(0.5)).map(|r| (r * force).abs());
    let d = (right.support_forces(Unit::Force(0.5))[1] * force).abs();
    let expected = [a, a, b, d];
    println!("1x bearing forces {got:?}, closed form {expected:?} (joint force {force} N, k_t delta {})", k_t * offset);
    // The quasi-static response differs from the static one by (5 / 2000)^2 = 6e-6; the static
    // modes of the connection make the Ritz solution exact.
    for (g, e) in got.iter().zip(expected) {
        assert!((g / e - 1.0).abs() < 2e-5, "{g} vs {e}");
    }
}

/// A unit lateral force or couple on a beam on two springs.
#[derive(Clone, Copy)]
enum Unit {
    Force(f64),
    Couple(f64),
}

impl TwoSupportBeam {
    /// The support forces (along +y) that hold the unit load (+y force, or +z couple).
    fn support_forces(&self, load: Unit) -> [f64; 2] {
        let [(a, _), (b, _)] = self.supports;
        match load {
            Unit::Force(x) => [-(b - x) / (b - a), -(x - a) / (b - a)],
            Unit::Couple(_) => [1.0 / (b - a), -1.0 / (b - a)],
        }
    }

    /// The bending moment and shear at x of the loads right of x (the unit load and its
    /// support forces).
    fn internal(&self, load: Unit, x: f64) -> (f64, f64) {
        let forces = self.supports.iter().zip(self.support_forces(load)).map(|((xs, _), s)| (*xs, s)).chain(match load {
            Unit::Force(xl) => Some((xl, 1.0)),
            Unit::Couple(_) => None,
        });
        let (mut moment, mut shear) = (0.0, 0.0);
        for (xf, f) in forces.filter(|(xf, _)| *xf > x) {
            moment += f * (xf - x);
            shear += f;
        }
        if let Unit::Couple(xc) = load {
            if xc > x {
                moment += 1.0;
            }
        }
        (moment, shear)
    }

    /// The displacement conjugate to load `b` (deflection or rotation at its point) per unit load
    /// `a`: the bilinear form of the strain energy (bending, shear, springs) over [x0, x1].
    fn influence(&self, span: (f64, f64), a: Unit, b: Unit) -> f64 {
        let (ei, shear_stiffness) = section_stiffness();
        let at = |u: Unit| match u {
            Unit::Force(x) | Unit::Couple(x) => x,
        };
        let mut breaks = [span.0, span.1, at(a), at(b), self.supports[0].0, self.supports[1].0];
        breaks.sort_by(f64::total_cmp);
        let mut integral = 0.0;
        for pair in breaks.windows(2) {
            let (x0, x1) = (pair[0], pair[1]);
            if x1 - x0 < 1e-12 {
                continue;
            }
            let inside = |x: f64| x0 + 1e-12 * (x1 - x0) + (x - x0) * (1.0 - 2e-12);
            let product = |x: f64| {
                let ((ma, va), (mb, vb)) = (self.internal(a, inside(x)), self.internal(b, inside(x)));
                (ma * mb / ei, va * vb / shear_stiffness)
            };
            let (p0, pm, p1) = (product(x0), product(0.5 * (x0 + x1)), product(x1));
            integral += (x1 - x0) / 6.0 * (p0.0 + 4.0 * pm.0 + p1.0) + (x1 - x0) * pm.1;
        }
        let springs: f64 = self.support_forces(a).iter().zip(self.support_forces(b)).zip(self.supports).map(|((p, q), (_, k))| p * q / k).sum();
        integral + springs
    }
}

#[test]
fn a_universal_joint_across_an_angle_loads_the_bearings_at_2x_with_its_secondary_couple() {
    let (k_t, angle, torque) = (2e6, 0.02, 150.0);
    let mut f = fmu(&coupled_halves(k_t));
    for b in ["A", "B", "C", "D"] {
        f.set_flag(&format!("{b}.linear"), true).unwrap();
        f.set(&format!("{b}.d_linear"), 3e3).unwrap();
    }
    f.set("coupling.misalignment.angle", angle).unwrap();
    f.set("coupling.misalignment.offset", 1e-4).unwrap();
    f.set("drive.torque", torque).unwrap();
    let got = slow_spin_amplitudes(&mut f, &["A.y.force", "A.z.force", "B.y.force", "C.z.force", "D.y.force"], 2.0);
    // The couple's 2x part, of amplitude T tan(alpha) / 2 in each plane, on the driving face (and
    // its opposite on the driven one); the connection's spring carries the force P that makes the
    // faces' deflections compatible, P = -M (a_L + a_R) / (1 / k_t + f_L + f_R), with a the faces'
    // deflection per unit couple and f per unit force (unit-load method); the stationary offset
    // and the couple's constant part give no 2x.
    let couple = 0.5 * torque * angle.tan();
    let (left, right) = (TwoSupportBeam { supports: [(0.1, STIFFNESS), (0.4, STIFFNESS)] }, TwoSupportBeam { supports: [(0.65, STIFFNESS), (0.95, STIFFNESS)] });
    let (l, r) = ((0.0, 0.5), (0.5, 1.0));
    let a = left.influence(l, Unit::Couple(0.5), Unit::Force(0.5)) + right.influence(r, Unit::Couple(0.5), Unit::Force(0.5));
    let flexibility = left.influence(l, Unit::Force(0.5), Unit::Force(0.5)) + right.influence(r, Unit::Force(0.5), Unit::Force(0.5));
    let force = -couple * a / (1.0 / k_t + flexibility);
    let combine = |beam: &TwoSupportBeam, sign: f64, i: usize| (sign * (force * beam.support_forces(Unit::Force(0.5))[i] + couple * beam.support_forces(Unit::Couple(0.5))[i])).abs();
    let (sa, sb, sc, sd) = (combine(&left, 1.0, 0), combine(&left, 1.0, 1), combine(&right, -1.0, 0), combine(&right, -1.0, 1));
    let expected = [sa, sa, sb, sc, sd];
    println!("2x bearing forces {got:?}, closed form {expected:?} (couple {couple} N m, joint force {force} N)");
    for (g, e) in got.iter().zip(expected) {
        assert!((g / e - 1.0).abs() < 1e-4, "{g} vs {e}");
    }
    // Without the universal joint the connection gives no 2x.
    let mut plain = fmu(&coupled_halves(k_t));
    for b in ["A", "B", "C", "D"] {
        plain.set_flag(&format!("{b}.linear"), true).unwrap();
        plain.set(&format!("{b}.d_linear"), 3e3).unwrap();
    }
    plain.set("coupling.misalignment.angle", angle).unwrap();
    plain.set_flag("coupling.misalignment.universal_joint", false).unwrap();
    plain.set("drive.torque", torque).unwrap();
    let none = slow_spin_amplitudes(&mut plain, &["A.y.force"], 2.0);
    assert!(none[0] < 1e-9 * sa, "{none:?}");
}

/// A crack and a misalignment switched on at a communication point of a running instance (as a
/// campaign branches them from a healthy run-in) act as the same faults set before initialization
/// with their onset at that point, bit for bit; and a state saved after the switch carries them
/// into a fresh instance.
#[test]
fn structural_faults_injected_while_running_equal_faults_planned_with_their_onset() {
    use fmi_slave::bytes::{ByteReader, ByteWriter};
    use fmi_slave::CoSimModel;
    let toml = coupled_halves(2e6).replace("static_loads = [\"connections\"]", "static_loads = [\"connections\", \"crack\"]");
    let (h, onset) = (1e-4, 0.005);
    let setup = |f: &mut fmu_rotor::RotorFmu| {
        f.set("spin.initial_speed", 300.0).unwrap();
        f.set_flag("spin.prescribed", true).unwrap();
        f.set("drive.speed", 300.0).unwrap();
        f.set("drive.torque", 40.0).unwrap();
        f.set("crack.x", 0.27).unwrap();
        for b in ["A", "B", "C", "D"] {
            f.set_flag(&format!("{b}.linear"), true).unwrap();
            f.set(&format!("{b}.d_linear"), 3e3).unwrap();
        }
    };
    let faults = |f: &mut fmu_rotor::RotorFmu| {
        f.set("crack.depth", 0.3).unwrap();
        f.set("crack.angle", 0.4).unwrap();
        f.set("crack.t_onset", onset).unwrap();
        f.set("coupling.misalignment.offset", 30e-6).unwrap();
        f.set("coupling.misalignment.angle", 1e-3).unwrap();
        f.set("coupling.misalignment.runout", 20e-6).unwrap();
        f.set("coupling.misalignment.t_onset", onset).unwrap();
    };
    let names = ["A.y.force", "B.z.force", "C.y.displacement", "D.z.displacement", "spin.angle"];
    let read = |f: &mut fmu_rotor::RotorFmu| names.iter().map(|n| f.get(n).unwrap()).collect::<Vec<f64>>();
    let mut planned = fmu(&toml);
    setup(&mut planned);
    faults(&mut planned);
    planned.initialize().unwrap();
    let mut injected = fmu(&toml);
    setup(&mut injected);
    injected.initialize().unwrap();
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let t = run(&mut planned, 0.0, onset, h, |_, f| a.push(read(f)));
    run(&mut injected, 0.0, onset, h, |_, f| b.push(read(f)));
    faults(&mut injected);
    let mut w = ByteWriter::new();
    fmu_rotor::RotorFmu::write_state(&injected.save_state(), &mut w);
    let bytes = w.into_bytes();
    let mut restored = fmu(&toml);
    restored.restore_state(&fmu_rotor::RotorFmu::read_state(&mut ByteReader::new(&bytes)).unwrap());
    let mut c = b.clone();
    run(&mut planned, t, 0.02, h, |_, f| a.push(read(f)));
    run(&mut injected, t, 0.02, h, |_, f| b.push(read(f)));
    run(&mut restored, t, 0.02, h, |_, f| c.push(read(f)));
    for ((x, y), z) in a.iter().zip(&b).zip(&c) {
        for ((u, v), w) in x.iter().zip(y).zip(z) {
            assert_eq!(u.to_bits(), v.to_bits(), "planned {x:?} vs injected {y:?}");
            assert_eq!(v.to_bits(), w.to_bits(), "injected {y:?} vs restored {z:?}");
        }
    }
    // The faults acted: the displacements after the onset differ from the healthy ones.
    let mut healthy = fmu(&toml);
    setup(&mut healthy);
    healthy.initialize().unwrap();
    let mut d = Vec::new();
    run(&mut healthy, 0.0, onset + 0.02, h, |_, f| d.push(read(f)));
    let last = a.len() - 1;
    assert!((a[last][2] - d[last][2]).abs() > 1e-7, "{} vs {}", a[last][2], d[last][2]);
}

/// The first forward critical speed of the 2x excitation, 2 Omega = omega_1(Omega), of the full FE
/// model on its bearings (the FE Campbell diagram), with the stiffness `extra` added (the crack's
/// mean stiffness loss), by bisection.
fn half_critical(toml: &str, extra: impl Fn(&mut faer::Mat<f64>)) -> f64 {
    let machine = machine::Machine::from_toml(toml).unwrap();
    let fe = rotor_model::FeModel::build(&machine, rotor_model::FeOptions::default()).unwrap();
    let mut k = fe.stiffness.to_dense();
    let support = fe.support.to_dense();
    for i in 0..k.nrows() {
        for j in 0..k.ncols() {
            k[(i, j)] += support[(i, j)];
        }
    }
    extra(&mut k);
    let pencil = rotor_model::campbell::WhirlPencil::new(&fe.mass.to_dense(), &fe.gyroscopic.to_dense(), &k).unwrap();
    let excess = |speed: f64| pencil.at(speed).unwrap().forward[0] - 2.0 * speed;
    let (mut low, mut high) = (1.0, 1e5);
    for _ in 0..100 {
        let mid = 0.5 * (low + high);
        if excess(mid) > 0.0 {
            low = mid;
        } else {
            high = mid;
        }
    }
    0.5 * (low + high)
}

/// The spin speed at which the full FE model's steady forward response at the probe (0.4 m) to a
/// 2x forward excitation by the crack's moment pair w peaks, with the crack's mean stiffness loss
/// and the bearings' damping: in r = y + i z at whirl nu = 2 Omega,
/// (K - nu^2 M + i nu D + 2 Omega nu P) U = w (the gyroscopic force 2 Omega P as in
/// tests/forced_response.rs), scanned around `near` and refined by golden section.
fn damped_peak(fe: &rotor_model::FeModel, site: &rotor_model::crack::CrackSite, mean_loss: f64, near: f64) -> f64 {
    use faer::c64;
    use faer::linalg::solvers::Solve;
    let (m, k, p, support) = (fe.mass.to_dense(), fe.stiffness.to_dense(), fe.gyroscopic.to_dense(), fe.support.to_dense());
    let n = fe.dofs();
    let probe = fe.node_at(0.4).unwrap();
    let response = |speed: f64| {
        let nu = 2.0 * speed;
        let w = &site.moment_load;
        let mut z = faer::Mat::<c64>::from_fn(n, n, |i, j| {
            c64::new(k[(i, j)] + support[(i, j)] - mean_loss * w[i] * w[j] - nu * nu * m[(i, j)] + 2.0 * speed * nu * p[(i, j)], 0.0)
        });
        for &node in &fe.amb_nodes {
            z[(2 * node, 2 * node)] += c64::new(0.0, nu * DAMPING);
        }
        let rhs = faer::Mat::from_fn(n, 1, |i, _| c64::new(w[i], 0.0));
        let u = z.partial_piv_lu().solve(&rhs);
        u[(2 * probe, 0)].norm()
    };
    let (mut a, mut b) = (0.9 * near, 1.1 * near);
    let golden = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..80 {
        let (x1, x2) = (b - golden * (b - a), a + golden * (b - a));
        if response(x1) > response(x2) {
            b = x2;
        } else {
            a = x1;
        }
    }
    0.5 * (a + b)
}

/// The 1x, 2x and 3x amplitudes of the probe's y over windows of 8 revolutions of a prescribed
/// run-up from `from` to `to` rad/s at `rate` rad/s^2 (after 0.5 s at `from`): (speed, [1x, 2x, 3x]).
fn run_up(f: &mut fmu_rotor::RotorFmu, from: f64, to: f64, rate: f64) -> Vec<(f64, [f64; 3])> {
    let h = 1e-4;
    f.set_flag("spin.prescribed", true).unwrap();
    f.set("spin.initial_speed", from).unwrap();
    f.set("drive.speed", from).unwrap();
    f.initialize().unwrap();
    let t0 = run(f, 0.0, 0.5, h, |_, _| {});
    let (mut angle, mut y, mut speed) = (Vec::new(), Vec::new(), Vec::new());
    run(f, t0, (to - from) / rate, h, |t, f| {
        f.set("drive.speed", from + rate * (t - t0 + h)).unwrap();
        angle.push(f.get("spin.angle").unwrap());
        y.push(f.get("probe.y").unwrap());
        speed.push(f.get("spin.speed").unwrap());
    });
    let mut windows = Vec::new();
    let mut start = 0;
    while start < angle.len() {
        let end = (start..angle.len()).find(|&i| angle[i] - angle[start] >= 8.0 * 2.0 * PI).unwrap_or(angle.len());
        if end == angle.len() {
            break;
        }
        let (phi, x) = (&angle[start..end], &y[start..end]);
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        let x: Vec<f64> = x.iter().map(|v| v - mean).collect();
        let amplitudes = [1.0, 2.0, 3.0].map(|k| common::harmonic(phi, &x, k).0);
        windows.push((speed[start..end].iter().sum::<f64>() / (end - start) as f64, amplitudes));
        start = end;
    }
    windows
}

/// The run-up's rate (rad/s^2).
const RATE: f64 = 10.0;
const DAMPING: f64 = 2e3;

#[test]
fn a_cracked_rotors_run_up_has_its_2x_peak_at_half_the_first_critical_speed() {
    let (crack_x, depth) = (0.42, 0.15);
    let toml = cracked_shaft(9.81, STIFFNESS, 0.4, "\"crack\"");
    let healthy = half_critical(&toml, |_| {});
    // The crack's mean stiffness: the hinge's loss kappa w w^T of each crack direction at the mean
    // opening 1/2, averaged over the rotor's turn (the two directions share it half and half).
    let machine = machine::Machine::from_toml(&toml).unwrap();
    let fe = rotor_model::FeModel::build(&machine, rotor_model::FeOptions::default()).unwrap();
    let site = rotor_model::crack::CrackSite::locate(&machine, &fe, crack_x).unwrap();
    let [c55, c44] = site.compliance(depth);
    let mean_loss = 0.5 * (site.stiffness_loss(0.5 * c55) + site.stiffness_loss(0.5 * c44));
    let cracked = half_critical(&toml, |k| {
        for (i, wi) in site.moment_load.iter().enumerate() {
            for (j, wj) in site.moment_load.iter().enumerate() {
                k[(i, j)] -= mean_loss * wi * wj;
            }
        }
    });
    let damped = damped_peak(&fe, &site, mean_loss, cracked);
    let mut f = fmu(&toml);
    common::linear_bearings(&mut f, STIFFNESS, DAMPING);
    f.set("crack.x", crack_x).unwrap();
    f.set("crack.depth", depth).unwrap();
    let windows = run_up(&mut f, 0.8 * healthy, 1.2 * healthy, RATE);
    let peak = (1..windows.len() - 1).max_by(|&i, &j| windows[i].1[1].total_cmp(&windows[j].1[1])).unwrap();
    // The peak's speed by a parabola through the window of the largest 2x and its neighbours.
    let [(s0, a0), (s1, a1), (s2, a2)] = [windows[peak - 1], windows[peak], windows[peak + 1]].map(|(s, a)| (s, a[1]));
    let vertex = s1 - 0.5 * ((s1 - s0).powi(2) * (a1 - a2) - (s1 - s2).powi(2) * (a1 - a0)) / ((s1 - s0) * (a1 - a2) - (s1 - s2) * (a1 - a0));
    println!("2x peak at {vertex:.2} rad/s (window {s1:.2}, {a1:e} m); FE half critical {healthy:.2} rad/s healthy, {cracked:.2} with the crack's mean stiffness, damped FE response's 2x peak {damped:.2}");
    for (s, a) in windows.iter().step_by(4) {
        println!("  {s:.1} rad/s: 1x {:.3e}, 2x {:.3e}, 3x {:.3e}", a[0], a[1], a[2]);
    }
    // A passage at 10 rad/s^2 lags the steady peak by about 0.35 rad/s (it moved by 1.4 rad/s from
    // 50 to 10 rad/s^2); the windows of 8 revolutions span 2 rad/s, the parabola interpolates.
    assert!((vertex / damped - 1.0).abs() < 1e-3, "2x peak at {vertex} rad/s, the damped FE response's at {damped} rad/s");
    // The damped peak lies 0.5 % above the undamped critical (the bearings' damping is not
    // proportional).
    assert!((vertex / cracked - 1.0).abs() < 0.01, "2x peak at {vertex} rad/s, half critical {cracked} rad/s");
    // The breathing gives 1x and 3x too; the healthy rotor (no imbalance) none of them.
    let (_, at_peak) = windows[peak];
    assert!(at_peak[0] > 1e-3 * at_peak[1] && at_peak[2] > 1e-3 * at_peak[1], "{at_peak:?}");
    let mut sound = fmu(&toml);
    common::linear_bearings(&mut sound, STIFFNESS, DAMPING);
    let sound_windows = run_up(&mut sound, 0.8 * healthy, 1.2 * healthy, RATE);
    let largest = sound_windows.iter().flat_map(|(_, a)| *a).fold(0.0, f64::max);
    assert!(largest < 1e-6 * at_peak[1], "healthy rotor: {largest:e} m");
}

/// A crack where the model has none refused with the reason, naming the variables: the RSM's
/// default crack.x (the middle, 5.25 m) lies in a hollow journal.
#[test]
fn a_crack_in_a_hollow_section_is_refused_naming_crack_x() {
    let rsm = include_str!("../../examples/rsm.toml");
    let mut f = fmu(rsm);
    f.initialize().unwrap();
    let e = f.set("crack.depth", 0.2).unwrap_err();
    assert!(e.contains("crack.depth") && e.contains("crack.x = 5.25 m") && e.contains("hollow"), "{e}");
    f.set("crack.depth", 0.0).unwrap();
    // Set explicitly there, the plant cannot be built: initialization fails with the reason.
    let mut g = fmu(rsm);
    g.set("crack.x", 3.0).unwrap();
    let e = g.initialize().unwrap_err();
    assert!(e.contains("crack.x = 3 m") && e.contains("section[3]") && e.contains("hollow"), "{e}");
    // On the solid generator core it acts.
    let mut h = fmu(rsm);
    h.set("crack.x", 8.0).unwrap();
    h.set("crack.depth", 0.2).unwrap();
    h.initialize().unwrap();
    assert!(h.state().tunables.crack.compliance[0] > 0.0);
}
