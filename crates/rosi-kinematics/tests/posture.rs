//! Posture regulation (eq. 3.35-3.39) and waypoint following on a simulated unicycle.

use rosi_kinematics::{
    ControlError, FollowerCommand, FollowerConfig, PolarError, Pose2, PostureController,
    PostureGains, Waypoint, WaypointFollower, wrap_angle,
};
use std::f64::consts::PI;

/// SplitMix64: a tiny seeded generator for reproducible random starts.
struct Rng(u64);
impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (z ^ (z >> 31)) as f64 / u64::MAX as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

const DT: f64 = 0.01;

#[test]
fn posture_regulation_reaches_the_goal_from_100_random_starts() {
    let ctrl = PostureController::new(PostureGains::default(), 1.0, 1.5).unwrap();
    let mut rng = Rng(42);
    let mut worst_time: f64 = 0.0;
    for start_index in 0..100 {
        let goal = Pose2::new(
            rng.range(-2.0, 2.0),
            rng.range(-2.0, 2.0),
            rng.range(-PI, PI),
        );
        let mut pose = Pose2::new(
            rng.range(-5.0, 5.0),
            rng.range(-5.0, 5.0),
            rng.range(-PI, PI),
        );
        let mut t = 0.0;
        let arrived = loop {
            let e = PolarError::between(&pose, &goal);
            if e.rho < 0.01 && wrap_angle(pose.yaw - goal.yaw).abs() < 1f64.to_radians() {
                break true;
            }
            if t > 300.0 {
                break false;
            }
            let (v, w) = ctrl.command(&pose, &goal).expect("finite pose and goal");
            assert!(v.abs() <= 1.0 + 1e-12 && w.abs() <= 1.5 + 1e-12);
            pose = pose.integrate(v, w, DT);
            t += DT;
        };
        assert!(
            arrived,
            "start {start_index}: stuck at {pose:?}, goal {goal:?}"
        );
        worst_time = worst_time.max(t);
    }
    println!("worst time to goal over 100 starts: {worst_time:.1} s");
}

#[test]
fn polar_angles_stay_in_the_half_open_interval() {
    let mut rng = Rng(7);
    for _ in 0..10_000 {
        let pose = Pose2::new(
            rng.range(-5.0, 5.0),
            rng.range(-5.0, 5.0),
            rng.range(-10.0, 10.0),
        );
        let goal = Pose2::new(
            rng.range(-5.0, 5.0),
            rng.range(-5.0, 5.0),
            rng.range(-10.0, 10.0),
        );
        let e = PolarError::between(&pose, &goal);
        for a in [e.alpha, e.beta] {
            assert!(a > -PI && a <= PI, "{a}");
        }
        assert!(e.alpha.abs() <= PI / 2.0 + 1e-12);
    }
    assert_eq!(wrap_angle(PI), PI);
    assert_eq!(wrap_angle(-PI), PI);
    assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
}

#[test]
fn gains_violating_the_stability_conditions_are_rejected() {
    let cases = [
        (0.0, 1.0, -0.5, "k_rho > 0"),
        (0.5, 1.0, 0.1, "k_beta < 0"),
        (0.5, 0.4, -0.1, "k_alpha - k_rho > 0"),
        (f64::NAN, 1.0, -0.1, "k_rho > 0"),
    ];
    for (kr, ka, kb, cond) in cases {
        match PostureGains::new(kr, ka, kb) {
            Err(ControlError::UnstableGains { condition, .. }) => assert_eq!(condition, cond),
            other => panic!("{kr} {ka} {kb}: {other:?}"),
        }
    }
    assert!(PostureGains::new(0.3, 0.8, -0.15).is_ok());
    assert!(PostureController::new(PostureGains::default(), 0.0, 1.0).is_err());
}

#[test]
fn a_pose_or_goal_that_is_not_finite_gives_no_speeds() {
    let ctrl = PostureController::new(PostureGains::default(), 0.5, 1.0).expect("controller");
    let finite = Pose2::new(1.0, -2.0, 0.3);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for (pose, goal, which) in [
            (Pose2::new(bad, 0.0, 0.0), finite, "pose"),
            (Pose2::new(0.0, 0.0, bad), finite, "pose"),
            (finite, Pose2::new(0.0, bad, 0.0), "goal"),
            (finite, Pose2::new(0.0, 0.0, bad), "goal"),
        ] {
            match ctrl.command(&pose, &goal) {
                Err(ControlError::NonFinitePose { which: w, .. }) => assert_eq!(w, which),
                other => panic!("{pose:?} -> {goal:?}: {other:?}"),
            }
        }
    }
    let (v, omega) = ctrl.command(&finite, &Pose2::default()).expect("finite");
    assert!(v.is_finite() && omega.is_finite() && v != 0.0);
}

#[test]
fn a_route_of_ten_waypoints_is_followed_to_its_end() {
    let route: Vec<Waypoint> = vec![
        Waypoint::new(2.0, 0.0),
        Waypoint::new(4.0, 1.0),
        Waypoint::new(5.0, 3.0),
        Waypoint::new(4.0, 5.0),
        Waypoint::new(2.0, 6.0),
        Waypoint::new(0.0, 5.0),
        Waypoint::new(-1.0, 3.0),
        Waypoint::new(-2.0, 1.0),
        Waypoint::new(-1.0, -1.0),
        Waypoint::with_heading(0.5, -1.5, 0.0),
    ];
    let config = FollowerConfig::default();
    let mut follower = WaypointFollower::new(route.clone(), config).unwrap();
    let mut pose = Pose2::new(0.0, 0.0, 0.0);
    let mut closest = vec![f64::INFINITY; route.len()];
    let mut visited_order = Vec::new();
    let mut t = 0.0;
    while t < 600.0 {
        match follower.command(&pose) {
            FollowerCommand::Arrived => break,
            // The integrated pose stays finite; breaking here fails the checks below.
            FollowerCommand::NoPose => break,
            FollowerCommand::Drive { v, omega, target } => {
                if visited_order.last() != Some(&target) {
                    visited_order.push(target);
                }
                pose = pose.integrate(v, omega, DT);
            }
        }
        for (c, w) in closest.iter_mut().zip(&route) {
            *c = c.min((w.x - pose.x).hypot(w.y - pose.y));
        }
        t += DT;
    }
    assert!(
        follower.is_finished(),
        "not finished after {t} s at {pose:?}"
    );
    assert_eq!(
        visited_order,
        (0..10).collect::<Vec<_>>(),
        "targets out of order"
    );
    for (i, c) in closest.iter().enumerate().take(9) {
        assert!(*c < config.pass_radius, "waypoint {i} missed by {c} m");
    }
    let last = route[9];
    assert!((last.x - pose.x).hypot(last.y - pose.y) < config.goal_tolerance);
    assert!(wrap_angle(pose.yaw).abs() < config.heading_tolerance);
    println!("route of 10 waypoints finished in {t:.1} s");
}

#[test]
fn bad_routes_are_rejected() {
    assert_eq!(
        WaypointFollower::new(vec![], FollowerConfig::default()).unwrap_err(),
        ControlError::EmptyRoute
    );
    let bad = vec![Waypoint::new(0.0, 0.0), Waypoint::new(f64::NAN, 1.0)];
    assert_eq!(
        WaypointFollower::new(bad, FollowerConfig::default()).unwrap_err(),
        ControlError::NonFiniteWaypoint { index: 1 }
    );
}

/// A NaN or infinite pose gives no speeds (not NaN ones), and the route is taken up again
/// where it was once a usable pose comes.
#[test]
fn a_pose_that_is_not_finite_stops_the_follower() {
    let route = vec![Waypoint::new(1.0, 0.0), Waypoint::new(2.0, 0.0)];
    let mut follower = WaypointFollower::new(route, FollowerConfig::default()).unwrap();
    let at = |x: f64| Pose2::new(x, 0.0, 0.0);
    // Past the first waypoint: the second is the target.
    let FollowerCommand::Drive { target, .. } = follower.command(&at(0.99)) else {
        unreachable!("a finite pose short of the goal drives");
    };
    assert_eq!(target, 1);
    for bad in [
        Pose2::new(f64::NAN, 0.0, 0.0),
        Pose2::new(0.0, f64::INFINITY, 0.0),
        Pose2::new(0.0, 0.0, f64::NAN),
    ] {
        assert_eq!(follower.command(&bad), FollowerCommand::NoPose);
    }
    assert_eq!(follower.target(), 1);
    assert!(matches!(
        follower.command(&at(1.5)),
        FollowerCommand::Drive { target: 1, v, omega } if v > 0.0 && omega.is_finite()
    ));
}
