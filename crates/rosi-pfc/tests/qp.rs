//! The clarabel controller against the PFC and against its constraints.

// Test and bench code outside #[test] functions: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;

use common::{Plant, Run};
use rosi_pfc::{
    Layout, Pfc, PfcConfig, ProcessModel, QpConfig, QpController, QpOutcome, Setpoint, SolverStatus,
};

fn run_qp(ctl: &mut QpController, plant: &mut Plant, sp: &Setpoint, steps: usize) -> (Run, usize) {
    let mut record = Run::default();
    let mut solved = 0;
    for _ in 0..steps {
        let m = plant.measure();
        let c = ctl.step(&m, sp).unwrap();
        solved += usize::from(c.outcome.solved());
        record.record(&m, &c.command);
        plant.apply(&c.command);
    }
    (record, solved)
}

fn run_pfc(pfc: &mut Pfc, plant: &mut Plant, sp: &Setpoint, steps: usize) -> Run {
    let mut record = Run::default();
    for _ in 0..steps {
        let m = plant.measure();
        let c = pfc.step(&m, sp).unwrap();
        record.record(&m, &c);
        plant.apply(&c);
    }
    record
}

#[test]
fn qp_and_pfc_agree_on_small_unconstrained_moves() {
    let model = ProcessModel::rosi(Layout::Single);
    let start = model.angle_of_lift(0.6).unwrap();
    // Both controllers look over the same 2 s: the PFC's coincidence points span the QP horizon.
    let config = PfcConfig {
        alpha: 0.9,
        coincidence_points: (1..=10).map(|i| 4 * i).collect(),
        ..PfcConfig::default()
    };
    let sp = Setpoint::lift(0.615, 0.9);
    let mut pfc = Pfc::new(config.clone(), model.clone()).unwrap();
    let mut qp = QpController::new(config, QpConfig::default(), model.clone()).unwrap();
    let steps = 100;
    let a = run_pfc(&mut pfc, &mut Plant::new(model.clone(), start), &sp, steps);
    let (b, solved) = run_qp(&mut qp, &mut Plant::new(model.clone(), start), &sp, steps);
    assert_eq!(solved, steps, "every QP step should solve");
    // Unconstrained: no limit was active in either loop.
    assert!(a.max_input() < 0.2 && b.max_input() < 0.2);
    let gap = a
        .lift
        .iter()
        .zip(&b.lift)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let first = (a.input[0][0], b.input[0][0]);
    println!("largest lift difference {gap:.2e} m over a 15 mm step; first moves {first:?} rad/s");
    assert!(gap < 1.5e-3, "trajectories differ by {gap} m");
    assert!(
        (first.0 - first.1).abs() < 0.05 * first.0.abs(),
        "{first:?}"
    );
    for r in [&a, &b] {
        assert!((r.lift.last().unwrap() - 0.615).abs() < 1e-3);
    }
}

#[test]
fn with_a_tight_rate_limit_the_qp_keeps_the_workspace_where_clamped_pfc_leaves_it() {
    let model = ProcessModel::rosi(Layout::Single);
    let lower = model.joint_bounds().0[0];
    // 0.2 rad/s^2: 0.01 rad/s per sample; braking from 0.24 rad/s takes 1.2 s and 0.14 rad.
    // Plain clamping (rate limit and saturator only, no workspace guard).
    let config = PfcConfig {
        rate_limit: Some(0.2),
        workspace_guard: false,
        ..PfcConfig::default()
    };
    // Lift 0.01 m needs the flippers raised beyond the -70 deg limit.
    let sp = Setpoint::lift(0.01, 0.5);
    let steps = 200;
    let mut pfc = Pfc::new(config.clone(), model.clone()).unwrap();
    let clamped = run_pfc(&mut pfc, &mut Plant::new(model.clone(), 0.3), &sp, steps);
    let mut qp = QpController::new(config, QpConfig::default(), model.clone()).unwrap();
    let (r, solved) = run_qp(&mut qp, &mut Plant::new(model.clone(), 0.3), &sp, steps);
    println!(
        "clamped PFC lowest angle {:.2} deg, QP lowest {:.4} deg (limit {:.1}); QP solved {solved}/{steps}, max |du| {:.5}",
        clamped.angle_range.0.to_degrees(),
        r.angle_range.0.to_degrees(),
        lower.to_degrees(),
        r.max_input_step()
    );
    assert!(
        clamped.angle_range.0 < lower - 0.02,
        "plain clamping should overshoot the limit"
    );
    assert!(clamped.max_input_step() <= 0.01 + 1e-12);
    assert_eq!(solved, steps);
    assert!(
        r.angle_range.0 >= lower - 1e-6,
        "QP left the workspace: {}",
        r.angle_range.0
    );
    assert!(
        r.max_input_step() <= 0.01 + 1e-7,
        "QP broke the rate limit: {}",
        r.max_input_step()
    );
    assert!(r.max_input() <= 0.24 + 1e-7);
    // And it does approach the limit rather than stopping early.
    assert!(r.angle_range.0 < lower + 0.02);
}

#[test]
fn paired_qp_respects_the_pitch_bounds() {
    let model = ProcessModel::rosi(Layout::Paired);
    let config = PfcConfig {
        layout: Layout::Paired,
        ..PfcConfig::default()
    };
    let qp_config = QpConfig {
        pitch_min_deg: -4.0,
        pitch_max_deg: 4.0,
        ..QpConfig::default()
    };
    // Ask for 10 deg nose down, beyond the bound.
    let sp = Setpoint {
        lift: 0.5,
        pitch: 10f64.to_radians(),
        alpha: 0.7,
    };
    let mut qp = QpController::new(config.clone(), qp_config, model.clone()).unwrap();
    let (r, solved) = run_qp(&mut qp, &mut Plant::new(model.clone(), 0.0), &sp, 200);
    let highest = r.pitch.iter().fold(f64::NEG_INFINITY, |m, &p| m.max(p));
    println!(
        "paired QP highest pitch {:.3} deg (bound 4), solved {solved}/200",
        highest.to_degrees()
    );
    assert_eq!(solved, 200);
    assert!(
        highest <= 4f64.to_radians() + 1e-5,
        "{}",
        highest.to_degrees()
    );
    assert!((highest - 4f64.to_radians()).abs() < 0.2f64.to_radians());
    assert!((r.lift.last().unwrap() - 0.5).abs() < 5e-3);
    // The PFC alone (no pitch bounds) goes to the 10 deg asked for.
    let mut pfc = Pfc::new(config, model.clone()).unwrap();
    let free = run_pfc(&mut pfc, &mut Plant::new(model, 0.0), &sp, 200);
    assert!((free.pitch.last().unwrap() - sp.pitch).abs() < 1e-3);
}

#[test]
fn infeasible_problems_fall_back_to_the_pfc_move_and_say_so() {
    let model = ProcessModel::rosi(Layout::Single);
    let upper = model.joint_bounds().1[0];
    let mut qp =
        QpController::new(PfcConfig::default(), QpConfig::default(), model.clone()).unwrap();
    // Flippers already 0.2 rad beyond the upper limit: no speed sequence satisfies the bound.
    let m = model
        .measure(&rosi_kinematics::FlipperAngles::repeat(upper + 0.2))
        .unwrap();
    let c = qp.step(&m, &Setpoint::lift(0.4, 0.5)).unwrap();
    assert!(
        matches!(c.outcome, QpOutcome::SolverFallback(_)),
        "{:?}",
        c.outcome
    );
    assert_eq!(c.command.requested, c.pfc_move);
    // The guard lets the fallback move only back into the workspace.
    assert!(c.command.input[0] <= 0.0);

    // An iteration limit too small to converge is reported as such, with the PFC move applied.
    let tight = QpConfig {
        max_iterations: 1,
        ..QpConfig::default()
    };
    let mut qp = QpController::new(PfcConfig::default(), tight, model.clone()).unwrap();
    let m = model
        .measure(&rosi_kinematics::FlipperAngles::repeat(0.2))
        .unwrap();
    let c = qp.step(&m, &Setpoint::lift(0.5, 0.5)).unwrap();
    assert_eq!(
        c.outcome,
        QpOutcome::SolverFallback(SolverStatus::MaxIterations)
    );
    assert_eq!(c.command.requested, c.pfc_move);
}
