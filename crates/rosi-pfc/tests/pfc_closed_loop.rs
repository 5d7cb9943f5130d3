//! PFC in closed loop with the kinematic plant `theta_dot = u` (0.05 s, saturation 0.24 rad/s).

// Test and bench code outside #[test] functions: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;

use common::{DT, Plant, Run};
use rosi_kinematics::FlipperAngles;
use rosi_pfc::{Layout, Pfc, PfcConfig, ProcessModel, Setpoint, StepError};

/// Runs `pfc` on `plant` toward `setpoint` for `seconds`.
fn run(pfc: &mut Pfc, plant: &mut Plant, setpoint: &Setpoint, seconds: f64) -> Run {
    let mut record = Run::default();
    for _ in 0..(seconds / DT).round() as usize {
        let m = plant.measure();
        let c = pfc.step(&m, setpoint).unwrap();
        record.record(&m, &c);
        plant.apply(&c);
    }
    record
}

fn lower_limit(model: &ProcessModel) -> f64 {
    model.joint_bounds().0[0]
}

#[test]
fn from_raised_flippers_reaches_the_references_without_overshoot() {
    let model = ProcessModel::rosi(Layout::Single);
    let (lower, upper) = (model.joint_bounds().0[0], model.joint_bounds().1[0]);
    // Table 5.1 (0.6 m, alpha 0.4) and the step and rail references of Tables 5.2 and 5.4.
    for (lift, alpha) in [
        (0.6, 0.4),
        (0.25, 0.5),
        (0.78, 0.4),
        (0.86, 0.3),
        (0.3, 0.3),
    ] {
        let mut pfc = Pfc::new(PfcConfig::default(), model.clone()).unwrap();
        let mut plant = Plant::new(model.clone(), lower);
        let start = plant.measure().lift;
        let r = run(&mut pfc, &mut plant, &Setpoint::lift(lift, alpha), 15.0);
        let overshoot = r.overshoot_percent(start, lift);
        let error = (r.lift.last().unwrap() - lift).abs();
        println!(
            "lift {lift} m alpha {alpha}: overshoot {overshoot:.4} %, steady-state error {:.2e} m, max |u| {:.4} rad/s",
            error,
            r.max_input()
        );
        assert!(overshoot < 2.0, "overshoot {overshoot} %");
        assert!(error < 1e-3, "steady-state error {error} m");
        assert!(r.max_input() <= 0.24 + 1e-12, "saturation exceeded");
        assert!(
            r.angle_range.0 >= lower && r.angle_range.1 <= upper,
            "{:?}",
            r.angle_range
        );
        // The saturator was active: the response is speed-limited, as in Fig. 5.21.
        assert!(r.max_input() > 0.239);
    }
}

#[test]
fn auto_compensation_removes_a_ten_percent_flipper_length_error() {
    let truth = ProcessModel::rosi(Layout::Single);
    for factor in [0.9, 1.1] {
        let wrong = ProcessModel::new(
            truth.kinematics().with_flipper_length_scaled(factor),
            Layout::Single,
        );
        let mut errors = [0.0; 2];
        for (k, compensate) in [true, false].into_iter().enumerate() {
            let config = PfcConfig {
                auto_compensation: compensate,
                ..PfcConfig::default()
            };
            let mut pfc = Pfc::new(config, wrong.clone()).unwrap();
            let mut plant = Plant::new(truth.clone(), lower_limit(&truth));
            let r = run(&mut pfc, &mut plant, &Setpoint::lift(0.6, 0.6), 20.0);
            errors[k] = (r.lift.last().unwrap() - 0.6).abs();
            println!(
                "model length x{factor}, auto-compensation {compensate}: steady-state error {:.2e} m, overshoot {:.3} %",
                errors[k],
                r.overshoot_percent(r.lift[0], 0.6)
            );
        }
        assert!(errors[0] < 1e-3, "with compensation: {} m", errors[0]);
        assert!(
            errors[1] > 1e-2,
            "without compensation the error should remain: {} m",
            errors[1]
        );
    }
}

#[test]
fn plant_and_model_swapped_also_compensates() {
    // The plant has the wrong (scaled) flippers and the controller the nominal ones.
    let nominal = ProcessModel::rosi(Layout::Single);
    let plant_model = ProcessModel::new(
        nominal.kinematics().with_flipper_length_scaled(0.9),
        Layout::Single,
    );
    let mut pfc = Pfc::new(PfcConfig::default(), nominal.clone()).unwrap();
    let mut plant = Plant::new(plant_model, lower_limit(&nominal));
    let r = run(&mut pfc, &mut plant, &Setpoint::lift(0.5, 0.5), 20.0);
    assert!((r.lift.last().unwrap() - 0.5).abs() < 1e-3);
}

#[test]
fn error_extrapolation_and_lambda_still_converge() {
    let model = ProcessModel::rosi(Layout::Single);
    for (degree, lambda, basis) in [(1, 0.0, 3), (2, 0.0, 2), (0, 1e-3, 1), (1, 1e-4, 2)] {
        let config = PfcConfig {
            error_degree: degree,
            lambda,
            basis_functions: basis,
            ..PfcConfig::default()
        };
        let mut pfc = Pfc::new(config, model.clone()).unwrap();
        let mut plant = Plant::new(model.clone(), 0.0);
        let r = run(&mut pfc, &mut plant, &Setpoint::lift(0.7, 0.8), 20.0);
        let error = (r.lift.last().unwrap() - 0.7).abs();
        assert!(
            error < 1e-3,
            "r {degree} lambda {lambda} nb {basis}: {error}"
        );
        assert!(r.overshoot_percent(r.lift[0], 0.7) < 2.0);
    }
}

#[test]
fn lambda_slows_the_first_move() {
    let model = ProcessModel::rosi(Layout::Single);
    let m = model.measure(&FlipperAngles::repeat(0.0)).unwrap();
    let first = |lambda: f64| {
        let config = PfcConfig {
            lambda,
            ..PfcConfig::default()
        };
        let mut pfc = Pfc::new(config, model.clone()).unwrap();
        pfc.step(&m, &Setpoint::lift(0.46, 0.9)).unwrap().requested[0]
    };
    let (free, penalised) = (first(0.0), first(0.5));
    println!("first move without lambda {free:.4} rad/s, with lambda 0.5: {penalised:.4} rad/s");
    assert!(
        free > 0.0 && penalised > 0.0 && penalised < 0.8 * free,
        "{free} {penalised}"
    );
}

#[test]
fn rate_limit_is_respected_and_the_model_sees_the_limited_move() {
    let model = ProcessModel::rosi(Layout::Single);
    let config = PfcConfig {
        rate_limit: Some(0.3),
        ..PfcConfig::default()
    };
    let mut pfc = Pfc::new(config, model.clone()).unwrap();
    let mut plant = Plant::new(model.clone(), lower_limit(&model));
    let r = run(&mut pfc, &mut plant, &Setpoint::lift(0.6, 0.4), 20.0);
    assert!(
        r.max_input_step() <= 0.3 * DT + 1e-12,
        "{}",
        r.max_input_step()
    );
    // No windup: the independent model integrates exactly the applied moves.
    let model_angle = pfc.model_angles().unwrap()[0];
    assert!((model_angle - plant.angles[0]).abs() < 1e-12);
    assert!((r.lift.last().unwrap() - 0.6).abs() < 1e-3);
    assert!(r.overshoot_percent(r.lift[0], 0.6) < 2.0);
}

#[test]
fn unreachable_references_stop_at_the_workspace_limit() {
    let model = ProcessModel::rosi(Layout::Single);
    let lower = lower_limit(&model);
    for rate in [None, Some(0.2)] {
        let config = PfcConfig {
            rate_limit: rate,
            ..PfcConfig::default()
        };
        let mut pfc = Pfc::new(config, model.clone()).unwrap();
        let mut plant = Plant::new(model.clone(), 0.5);
        // Lift 0 needs the flippers straight up, beyond the -70 deg limit.
        let r = run(&mut pfc, &mut plant, &Setpoint::lift(0.0, 0.5), 15.0);
        assert!(
            r.angle_range.0 >= lower - 1e-12,
            "{rate:?}: {}",
            r.angle_range.0
        );
        assert!(
            plant.angles[0] - lower < 0.01,
            "{rate:?}: stopped at {}",
            plant.angles[0]
        );
    }
}

#[test]
fn paired_layout_tracks_lift_and_pitch() {
    let model = ProcessModel::rosi(Layout::Paired);
    let config = PfcConfig {
        layout: Layout::Paired,
        ..PfcConfig::default()
    };
    let mut pfc = Pfc::new(config, model.clone()).unwrap();
    let mut plant = Plant::new(model.clone(), -0.8);
    let setpoint = Setpoint {
        lift: 0.6,
        pitch: (-5f64).to_radians(),
        alpha: 0.6,
    };
    let r = run(&mut pfc, &mut plant, &setpoint, 20.0);
    let (lift, pitch) = (*r.lift.last().unwrap(), *r.pitch.last().unwrap());
    println!(
        "paired: lift error {:.2e} m, pitch error {:.2e} rad",
        lift - 0.6,
        pitch - setpoint.pitch
    );
    assert!((lift - 0.6).abs() < 1e-3);
    assert!((pitch - setpoint.pitch).abs() < 1e-3);
    assert!(r.max_input() <= 0.24 + 1e-12);
    // Front and rear really move differently.
    assert!((plant.angles[0] - plant.angles[1]).abs() > 0.05);
}

#[test]
fn bad_inputs_are_errors_and_leave_the_state_unchanged() {
    let model = ProcessModel::rosi(Layout::Single);
    let mut pfc = Pfc::new(PfcConfig::default(), model.clone()).unwrap();
    let good = model.measure(&FlipperAngles::repeat(0.2)).unwrap();
    let sp = Setpoint::lift(0.5, 0.5);
    pfc.step(&good, &sp).unwrap();
    let before = pfc.model_angles();
    let mut bad = good;
    bad.lift = f64::NAN;
    assert_eq!(
        pfc.step(&bad, &sp),
        Err(StepError::NonFiniteMeasurement { field: "lift" })
    );
    bad = good;
    bad.angles[2] = f64::INFINITY;
    assert!(matches!(
        pfc.step(&bad, &sp),
        Err(StepError::NonFiniteMeasurement { field: "angles" })
    ));
    assert!(matches!(
        pfc.step(&good, &Setpoint::lift(0.5, 1.0)),
        Err(StepError::InvalidSetpoint { field: "alpha", .. })
    ));
    assert!(matches!(
        pfc.step(&good, &Setpoint::lift(f64::NAN, 0.5)),
        Err(StepError::InvalidSetpoint { field: "lift", .. })
    ));
    assert_eq!(pfc.model_angles(), before);
    assert!(model.measure(&FlipperAngles::repeat(f64::NAN)).is_err());
}

#[test]
fn config_and_model_must_agree() {
    let model = ProcessModel::rosi(Layout::Single);
    let paired = PfcConfig {
        layout: Layout::Paired,
        ..PfcConfig::default()
    };
    assert!(Pfc::new(paired, model.clone()).is_err());
    let fast = PfcConfig {
        max_speed: 1.0,
        ..PfcConfig::default()
    };
    let e = Pfc::new(fast, model).unwrap_err();
    assert!(e.to_string().contains("pfc.max_speed"), "{e}");
}
