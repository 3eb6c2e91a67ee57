//! The FMU layer (fmu.rs): the variable table, get/set, do_step and FMU states, checked against the
//! controller library driven directly with the same settings.

#![allow(clippy::needless_range_loop)] // i indexes channels in several parallel tables

mod common;

use std::ops::Range;

use common::*;
use fmi_slave::bytes::{ByteReader, ByteWriter};
use fmi_slave::model_description::{Causality, VarType, Variability};
use fmi_slave::{CoSimModel, StepOutcome};
use fmu_amb::fmu::{AmbFmu, MODEL_IDENTIFIER};
use fmu_amb::*;

const GUID: &str = "{00000000-0000-0000-0000-000000000001}";
const T2: f64 = 1e-4;

fn config() -> ControllerConfig {
    let y = channel(1.0, 2.0, PidGains { a_pr: 5.0e3, b_dif: 1.0, c_int: 1.0e5 });
    let mut x = y.clone();
    x.feed_forward = FeedForward::Weight { m0: 7.5, g: 9.81 };
    ControllerConfig::new(
        T2,
        ControlMode::Pid,
        vec![
            BearingConfig { name: "top".into(), t0: 0.0, axes: BearingAxes::Radial { y: y.clone(), z: y } },
            BearingConfig { name: "axial".into(), t0: 0.0, axes: BearingAxes::Axial { x } },
        ],
    )
    .unwrap()
}

fn vr(fmu: &AmbFmu, name: &str) -> u32 {
    fmu.description().variables.iter().find(|v| v.name == name).unwrap_or_else(|| panic!("no variable {name}")).value_reference
}

#[test]
fn the_table_validates_and_names_every_channel() {
    let fmu = AmbFmu::new(&config(), MODEL_IDENTIFIER, GUID).unwrap();
    let md = fmu.description();
    let xml = md.to_xml().unwrap();
    for name in ["top.y.Ys", "top.z.Icc_plus", "axial.x.Icc_minus", "axial.x.A_pr", "top.t0", "T2", "mode", "top.y.fault.no_force"] {
        assert!(xml.contains(&format!("name=\"{name}\"")), "{name}");
    }
    // 3 channels x 30 Reals + T2 + 2 bearings' t0; 3 x 5 Booleans; mode and 3 x (2 seeds and
    // the count of lost samples) Integers.
    let count = |t: VarType| md.variables.iter().filter(|v| v.var_type() == t).count();
    assert_eq!((count(VarType::Real), count(VarType::Boolean), count(VarType::Integer)), (93, 15, 10));
    let out = md.variables.iter().find(|v| v.name == "top.y.Icc_plus").unwrap();
    assert_eq!((out.causality, out.variability), (Causality::Output, Variability::Discrete));
    assert_eq!(out.dependencies, Some(vec![]), "no direct feedthrough (one-sample delay)");
    let gain = md.variables.iter().find(|v| v.name == "top.y.A_pr").unwrap();
    assert_eq!(gain.variability, Variability::Tunable);
}

#[test]
fn the_fmu_computes_what_the_library_computes() {
    // Parameters changed through the FMU before initialization, then the same run both ways.
    let mut fmu = AmbFmu::new(&config(), MODEL_IDENTIFIER, GUID).unwrap();
    fmu.setup_experiment(0.0, None, None).unwrap();
    let a = vr(&fmu, "top.z.A_pr");
    fmu.set_real(a, 7.0e3).unwrap();
    let t_fail = vr(&fmu, "top.y.fault.t_fail");
    fmu.set_real(t_fail, 0.01).unwrap();
    let no_force = vr(&fmu, "top.y.fault.no_force");
    fmu.set_boolean(no_force, true).unwrap();
    fmu.initialize().unwrap();

    let mut bearings = config().bearings().to_vec();
    if let BearingAxes::Radial { y, z } = &mut bearings[0].axes {
        z.pid.a_pr = 7.0e3;
        y.faults.no_force_from = Some(0.01);
    }
    let cfg = ControllerConfig::new(T2, ControlMode::Pid, bearings).unwrap();
    let mut ctl = Controller::new(&cfg, 0.0);

    let names = ["top.y", "top.z", "axial.x"];
    let ys: Vec<u32> = names.iter().map(|n| vr(&fmu, &format!("{n}.Ys"))).collect();
    let outs: Vec<[u32; 4]> = names
        .iter()
        .map(|n| ["Icc_plus", "Icc_minus", "I_star", "error"].map(|q| vr(&fmu, &format!("{n}.{q}"))))
        .collect();
    for n in 0..300 {
        let t = n as f64 * T2;
        for i in 0..3 {
            let y = signal(t + 1e-3 * i as f64);
            fmu.set_real(ys[i], y).unwrap();
            ctl.set_sensor(i, y);
        }
        assert_eq!(fmu.step(t, T2), StepOutcome::Ok);
        ctl.do_step(t, T2).unwrap();
        for i in 0..3 {
            let o = ctl.outputs(i);
            let got = outs[i].map(|v| fmu.get_real(v).unwrap());
            assert_eq!(got, [o.i_cc_plus, o.i_cc_minus, o.i_star, o.y_used], "n = {n}, channel {}", names[i]);
        }
    }
    // The fault took effect (t = 0.03 > t_fail).
    assert_eq!(fmu.get_real(outs[0][0]).unwrap(), 0.0);
}

#[test]
fn tuning_a_gain_during_the_run_is_seen_by_get_and_by_the_law() {
    let mut fmu = AmbFmu::new(&config(), MODEL_IDENTIFIER, GUID).unwrap();
    fmu.initialize().unwrap();
    let a = vr(&fmu, "top.y.A_pr");
    let c = vr(&fmu, "top.y.C_int");
    let ys = vr(&fmu, "top.y.Ys");
    let i_star = vr(&fmu, "top.y.I_star");
    fmu.set_real(c, 0.0).unwrap();
    fmu.set_real(ys, 1e-5).unwrap();
    for n in 0..3 {
        fmu.step(n as f64 * T2, T2);
    }
    fmu.set_real(a, 2.0e4).unwrap();
    assert_eq!(fmu.get_real(a).unwrap(), 2.0e4);
    fmu.step(3.0 * T2, T2);
    // Constant input: I* = A_pr Y (difference term 0).
    assert_eq!(fmu.get_real(i_star).unwrap(), 2.0e4 * 1e-5);
}

#[test]
fn invalid_parameters_are_refused_at_initialization_naming_the_setting() {
    let mut fmu = AmbFmu::new(&config(), MODEL_IDENTIFIER, GUID).unwrap();
    let imax = vr(&fmu, "axial.x.Imax");
    fmu.set_real(imax, 0.5).unwrap();
    let e = fmu.initialize().unwrap_err();
    assert!(e.contains("bearings[1].x.imax"), "{e}");
    let t2 = vr(&fmu, "T2");
    fmu.set_real(imax, 2.0).unwrap();
    fmu.set_real(t2, 0.0).unwrap();
    let e = fmu.initialize().unwrap_err();
    assert!(e.contains("`t2`"), "{e}");
}

#[test]
fn inexact_sampling_warns_once_through_the_step_status() {
    let mut fmu = AmbFmu::new(&config(), MODEL_IDENTIFIER, GUID).unwrap();
    fmu.initialize().unwrap();
    let h = 0.3 * T2;
    let mut warnings = Vec::new();
    for n in 0..50 {
        if let StepOutcome::Warning(m) = fmu.step(n as f64 * h, h) {
            warnings.push((n, m));
        }
    }
    // The first step (0, 0.3 T2) samples at t = 0 exactly; t_1 = T2 falls inside step 3
    // [0.9 T2, 1.2 T2): one warning listing the three channels, then none.
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert_eq!(warnings[0].0, 3);
    assert_eq!(warnings[0].1.lines().count(), 3);
    assert!(warnings[0].1.contains("top.y") && warnings[0].1.contains("divides T2"));
}

#[test]
fn serialized_state_continues_bit_identically() {
    let mut fmu = AmbFmu::new(&config(), MODEL_IDENTIFIER, GUID).unwrap();
    fmu.initialize().unwrap();
    let ys = vr(&fmu, "top.z.Ys");
    let out = vr(&fmu, "top.z.Icc_plus");
    let drive = |fmu: &mut AmbFmu, steps: Range<usize>| {
        output_bits(fmu, out, steps, |fmu, t| fmu.set_real(ys, signal(t)).unwrap())
    };
    drive(&mut fmu, 0..200);
    let bytes = serialized(&fmu);
    let reference = drive(&mut fmu, 200..600);
    let mut other = restored(&bytes);
    assert_eq!(drive(&mut other, 200..600), reference);
}

/// The bits of output `out` after each communication step n T2 of `steps`, `before(fmu, t)` setting
/// the inputs of the step at t.
fn output_bits(fmu: &mut AmbFmu, out: u32, steps: Range<usize>, mut before: impl FnMut(&mut AmbFmu, f64)) -> Vec<u64> {
    steps
        .map(|n| {
            let t = n as f64 * T2;
            before(fmu, t);
            fmu.step(t, T2);
            fmu.get_real(out).unwrap().to_bits()
        })
        .collect()
}

/// The FMU's state as the bytes fmi2SerializeFMUstate hands out.
fn serialized(fmu: &AmbFmu) -> Vec<u8> {
    let mut w = ByteWriter::new();
    AmbFmu::write_state(&fmu.save_state(), &mut w);
    w.into_bytes()
}

/// A fresh instance of the test configuration set to the serialized state `bytes` (all of them read).
fn restored(bytes: &[u8]) -> AmbFmu {
    let mut other = AmbFmu::new(&config(), MODEL_IDENTIFIER, GUID).unwrap();
    let mut r = ByteReader::new(bytes);
    let st = AmbFmu::read_state(&mut r).unwrap();
    r.finish().unwrap();
    other.restore_state(&st);
    other
}

/// The sine generator against the same sine driven by the master through `I_exc`: with the sensor
/// at zero the law adds nothing, so I* is the excitation read at the latest sample, and the two
/// runs agree sample for sample (to rounding: the generator takes t_k from the sampler's clock,
/// the master n T2).
#[test]
fn the_probe_equals_the_same_sine_driven_through_i_exc() {
    let (amplitude, frequency) = (0.25, 137.0);
    let sine = |t: f64| amplitude * (std::f64::consts::TAU * frequency * t).sin();
    let run = |use_probe: bool| -> Vec<f64> {
        let mut fmu = AmbFmu::new(&config(), MODEL_IDENTIFIER, GUID).unwrap();
        let (amp, freq, exc, i_star) =
            (vr(&fmu, "top.y.probe.amplitude"), vr(&fmu, "top.y.probe.frequency"), vr(&fmu, "top.y.I_exc"), vr(&fmu, "top.y.I_star"));
        fmu.initialize().unwrap();
        if use_probe {
            fmu.set_real(amp, amplitude).unwrap();
            fmu.set_real(freq, frequency).unwrap();
            assert_eq!((fmu.get_real(amp).unwrap(), fmu.get_real(freq).unwrap()), (amplitude, frequency));
        }
        (0..400)
            .map(|n| {
                let t = n as f64 * T2;
                if !use_probe {
                    fmu.set_real(exc, sine(t)).unwrap();
                }
                fmu.step(t, T2);
                fmu.get_real(i_star).unwrap()
            })
            .collect()
    };
    let (probed, driven) = (run(true), run(false));
    assert!(driven.iter().map(|x| x.abs()).fold(0.0, f64::max) > 0.99 * amplitude);
    for (n, (a, b)) in probed.iter().zip(&driven).enumerate() {
        assert!((a - b).abs() < 1e-12, "step {n}: probe {a} vs I_exc {b}");
    }
}

#[test]
fn a_probe_above_the_nyquist_frequency_is_refused_naming_it() {
    let mut fmu = AmbFmu::new(&config(), MODEL_IDENTIFIER, GUID).unwrap();
    let freq = vr(&fmu, "top.z.probe.frequency");
    fmu.set_real(freq, 6000.0).unwrap();
    let e = fmu.initialize().unwrap_err();
    assert!(e.contains("bearings[0].z.probe.frequency") && e.contains("5000 Hz"), "{e}");
    fmu.set_real(freq, 100.0).unwrap();
    fmu.initialize().unwrap();
    let e = fmu.set_real(freq, 5000.0).unwrap_err();
    assert!(e.contains("top.z.probe.frequency") && e.contains("Nyquist"), "{e}");
    assert_eq!(fmu.get_real(freq).unwrap(), 100.0, "a refused value leaves the probe as it was");
}

#[test]
fn a_serialized_state_keeps_the_probe_and_its_phase() {
    let mut fmu = AmbFmu::new(&config(), MODEL_IDENTIFIER, GUID).unwrap();
    fmu.initialize().unwrap();
    let (amp, freq, out) = (vr(&fmu, "axial.x.probe.amplitude"), vr(&fmu, "axial.x.probe.frequency"), vr(&fmu, "axial.x.I_star"));
    fmu.set_real(amp, 0.1).unwrap();
    fmu.set_real(freq, 333.0).unwrap();
    output_bits(&mut fmu, out, 0..100, |_, _| {});
    let bytes = serialized(&fmu);
    let reference = output_bits(&mut fmu, out, 100..300, |_, _| {});
    let mut other = restored(&bytes);
    assert_eq!((other.get_real(amp).unwrap(), other.get_real(freq).unwrap()), (0.1, 333.0));
    assert_eq!(output_bits(&mut other, out, 100..300, |_, _| {}), reference);
}
