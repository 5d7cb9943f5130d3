//! What the tracks do while the sequence handles the flippers: drive straight ahead, or the
//! inspection task's route with the waypoint follower of `rosi-kinematics`.

use rosi_kinematics::{
    FollowerCommand, FollowerConfig, Pose2, RobotGeometry, Waypoint, WaypointFollower,
};
use rosi_pfc::State;

/// A forward speed the robot cannot drive a negotiation at.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("invalid forward speed {speed} m/s: must be > 0 and at most ROSI's {max} m/s")]
pub struct SpeedError {
    /// The speed asked for, m/s.
    pub speed: f64,
    /// The robot's largest linear speed, m/s.
    pub max: f64,
}

/// `speed`, m/s, if it is a forward speed the robot of `geometry` can drive: positive (the
/// sequence meets the obstacle with the front flippers) and at most its largest linear speed.
pub fn forward_speed(speed: f64, geometry: &RobotGeometry) -> Result<f64, SpeedError> {
    let max = geometry.drive.max_linear_speed;
    // Written so that NaN fails too.
    if speed > 0.0 && speed <= max {
        Ok(speed)
    } else {
        Err(SpeedError { speed, max })
    }
}

/// The drive of a run.
#[derive(Debug, Clone, PartialEq)]
pub enum Mission {
    /// Straight ahead at this speed, m/s.
    Straight {
        /// Forward speed, m/s.
        speed: f64,
    },
    /// Follow a route leg after leg (the inspection task).
    Route(Route),
}

impl Mission {
    /// The body velocity `(v, omega)` for the robot at `pose` (if known) while the sequence is
    /// in `state`.
    pub fn command(&mut self, pose: Option<&Pose2>, state: State) -> (f64, f64) {
        match self {
            Mission::Straight { speed } => (*speed, 0.0),
            Mission::Route(route) => pose.map_or((0.0, 0.0), |p| route.command(p, state)),
        }
    }
}

/// A route in legs, each ending at a stop (the inspection point, then the start), driven in
/// wheeled mode at the follower's cruise speed except in slow zones near known obstacles,
/// where the negotiation speed applies; while the sequence lifts the body over an obstacle
/// (states B to D) the robot drives straight at the negotiation speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    legs: Vec<WaypointFollower>,
    leg: usize,
    negotiation_speed: f64,
    slow_zones: Vec<(f64, f64)>,
}

impl Route {
    /// A route of `legs` (waypoints of each leg, the last one a stop) at `cruise_speed`,
    /// slowed to `negotiation_speed` where x lies in one of `slow_zones` (`[min, max]`, m).
    pub fn new(
        legs: Vec<Vec<Waypoint>>,
        cruise_speed: f64,
        negotiation_speed: f64,
        slow_zones: Vec<(f64, f64)>,
    ) -> Result<Self, rosi_kinematics::ControlError> {
        let config = FollowerConfig {
            cruise_speed,
            goal_tolerance: 0.05,
            ..FollowerConfig::default()
        };
        Ok(Self {
            legs: legs
                .into_iter()
                .map(|leg| WaypointFollower::new(leg, config))
                .collect::<Result<_, _>>()?,
            leg: 0,
            negotiation_speed,
            slow_zones,
        })
    }

    /// The inspection task: from `start` to `inspection` point and back, both on the x axis
    /// (the route of the `inspection` hall), with a slow zone `margin` m either side of the
    /// obstacle at `obstacle_x`.
    pub fn out_and_back(
        start: Pose2,
        inspection: (f64, f64),
        obstacle_x: f64,
        margin: f64,
        cruise_speed: f64,
        negotiation_speed: f64,
    ) -> Result<Self, rosi_kinematics::ControlError> {
        let (ix, iy) = inspection;
        // Turn back short of the inspection point's x, away from the obstacle, then home.
        let turn = ix - (ix - obstacle_x).signum() * 2.0;
        Self::new(
            vec![
                vec![Waypoint::new(ix, iy)],
                vec![
                    Waypoint::new(turn, start.y),
                    Waypoint::new(start.x, start.y),
                ],
            ],
            cruise_speed,
            negotiation_speed,
            vec![(obstacle_x - margin, obstacle_x + margin)],
        )
    }

    /// Index of the leg being driven (the number of legs when finished).
    pub fn leg(&self) -> usize {
        self.leg
    }

    fn command(&mut self, pose: &Pose2, state: State) -> (f64, f64) {
        if matches!(state, State::B | State::C | State::D) {
            return (self.negotiation_speed, 0.0);
        }
        while let Some(follower) = self.legs.get_mut(self.leg) {
            match follower.command(pose) {
                FollowerCommand::Drive { v, omega, .. } => {
                    let slow = self
                        .slow_zones
                        .iter()
                        .any(|&(lo, hi)| (lo..=hi).contains(&pose.x));
                    let v = if slow {
                        v.clamp(-self.negotiation_speed, self.negotiation_speed)
                    } else {
                        v
                    };
                    return (v, omega);
                }
                FollowerCommand::Arrived => self.leg += 1,
                FollowerCommand::NoPose => return (0.0, 0.0),
            }
        }
        (0.0, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_forward_speed_is_positive_and_within_the_robots_limit() {
        let rosi = RobotGeometry::rosi();
        let max = rosi.drive.max_linear_speed;
        for ok in [0.05, 0.13, max] {
            assert_eq!(forward_speed(ok, &rosi), Ok(ok));
        }
        for bad in [0.0, -0.1, max + 1e-9, f64::NAN, f64::INFINITY] {
            let e = forward_speed(bad, &rosi).unwrap_err();
            assert_eq!(e.max, max);
            assert!(e.speed == bad || bad.is_nan() && e.speed.is_nan(), "{e}");
        }
    }

    /// Drives an ideal unicycle with the route's commands for `steps` periods of `dt`.
    fn drive(route: &mut Route, pose: &mut Pose2, dt: f64, steps: usize) -> Vec<Pose2> {
        let mut path = Vec::with_capacity(steps);
        for _ in 0..steps {
            let (v, omega) = route.command(pose, State::A);
            pose.x += v * pose.yaw.cos() * dt;
            pose.y += v * pose.yaw.sin() * dt;
            pose.yaw += omega * dt;
            path.push(*pose);
        }
        path
    }

    #[test]
    fn out_and_back_reaches_the_point_then_returns_slowing_at_the_obstacle() {
        let start = Pose2::new(0.0, 0.0, 0.0);
        let mut route =
            Route::out_and_back(start, (20.0, 0.0), 8.0, 1.5, 0.4, 0.13).expect("a valid route");
        let mut pose = start;
        let dt = 0.05;
        let path = drive(&mut route, &mut pose, dt, 6000);
        let closest = path
            .iter()
            .map(|p| (p.x - 20.0).hypot(p.y))
            .fold(f64::INFINITY, f64::min);
        assert!(closest < 0.1, "closest approach {closest} m");
        assert_eq!(route.leg(), 2, "both legs driven");
        assert!(pose.x.hypot(pose.y) < 0.1, "ended at {pose:?}");
        // Every step inside the slow zone is at most the negotiation speed.
        for pair in path.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            if (6.5..=9.5).contains(&a.x) {
                let v = (b.x - a.x).hypot(b.y - a.y) / dt;
                assert!(v <= 0.13 + 1e-9, "{v} m/s at x = {}", a.x);
            }
        }
    }

    #[test]
    fn negotiating_an_obstacle_drives_straight_at_the_negotiation_speed() {
        let mut route = Route::out_and_back(Pose2::default(), (20.0, 0.0), 8.0, 1.5, 0.4, 0.13)
            .expect("a valid route");
        let pose = Pose2::new(8.0, 0.3, 0.2);
        for state in [State::B, State::C, State::D] {
            assert_eq!(route.command(&pose, state), (0.13, 0.0));
        }
    }
}
