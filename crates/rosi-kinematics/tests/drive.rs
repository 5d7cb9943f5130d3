//! Unicycle, differential drive and skid-steer models (thesis 3.6.1).

use proptest::prelude::*;
use rosi_kinematics::{DifferentialDrive, Pose2, RobotGeometry, SideSpeeds, SkidSteer};

proptest! {
    #[test]
    fn skid_steer_round_trips(v in -1.0f64..1.0, w in -2.0f64..2.0) {
        let s = SkidSteer::from_geometry(&RobotGeometry::rosi());
        let (v2, w2) = s.body_velocity(s.wheel_speeds(v, w));
        prop_assert!((v - v2).abs() < 1e-12 && (w - w2).abs() < 1e-12);
    }

    #[test]
    fn differential_drive_round_trips(v in -1.0f64..1.0, w in -2.0f64..2.0) {
        let d = DifferentialDrive::from_geometry(&RobotGeometry::rosi());
        let (v2, w2) = d.body_velocity(d.wheel_speeds(v, w));
        prop_assert!((v - v2).abs() < 1e-12 && (w - w2).abs() < 1e-12);
    }

    /// The exact arc step equals a fine Euler integration of eq. 3.32.
    #[test]
    fn unicycle_step_is_the_exact_arc(
        x in -5.0f64..5.0, y in -5.0f64..5.0, yaw in -3.1f64..3.1,
        v in -1.0f64..1.0, w in -1.0f64..1.0, dt in 0.0f64..2.0,
    ) {
        let start = Pose2::new(x, y, yaw);
        let exact = start.integrate(v, w, dt);
        let n = 20_000;
        let h = dt / n as f64;
        let (mut px, mut py, mut pa) = (x, y, yaw);
        for _ in 0..n {
            // Midpoint rule: second order, error ~ h^2.
            let mid = pa + 0.5 * w * h;
            px += v * h * mid.cos();
            py += v * h * mid.sin();
            pa += w * h;
        }
        prop_assert!((exact.x - px).abs() < 1e-9 && (exact.y - py).abs() < 1e-9);
        prop_assert!(rosi_kinematics::wrap_angle(exact.yaw - pa).abs() < 1e-9);
    }
}

#[test]
fn skid_steer_uses_rosi_parameters_and_module_sides() {
    let g = RobotGeometry::rosi();
    let s = SkidSteer::from_geometry(&g);
    // Straight ahead at 0.5 m/s: w = v / (lambda r).
    let w = s.wheel_speeds(0.5, 0.0);
    let expected = 0.5 / (0.965 * 0.1324);
    assert!((w.right - expected).abs() < 1e-12 && (w.left - expected).abs() < 1e-12);
    // Turning left (omega > 0): the right side runs faster; modules 1, 2 are right, 3, 4 left.
    let turn = s.wheel_speeds(0.0, 0.4);
    assert!(turn.right > 0.0 && turn.left < 0.0);
    assert_eq!(
        turn.per_module(),
        [turn.right, turn.right, turn.left, turn.left]
    );
    // Encoder readings back to sides: the mean of each side's two modules.
    assert_eq!(SideSpeeds::from_modules(turn.per_module()), turn);
    let sides = SideSpeeds::from_modules([1.0, 3.0, -2.0, 4.0]);
    assert_eq!((sides.right, sides.left), (2.0, 1.0));
    // Skid steering needs a larger speed difference than an ideal drive of the same track.
    let ideal = DifferentialDrive::from_geometry(&g).wheel_speeds(0.0, 0.4);
    assert!(turn.right - turn.left > ideal.right - ideal.left);
    let (v, omega) = s.body_velocity(SideSpeeds {
        right: 1.0,
        left: 1.0,
    });
    assert!((v - 0.965 * 0.1324).abs() < 1e-12 && omega.abs() < 1e-15);
}
