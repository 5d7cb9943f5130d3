//! Following a route of waypoints in wheeled mode.
//!
//! Intermediate waypoints are passed without stopping: the robot steers toward the current one
//! (`omega = k_heading * bearing`) at cruise speed, slowed by `cos(bearing)` so it turns before
//! it drives on, and switches to the next one inside `pass_radius`. The last waypoint is reached
//! with the polar posture regulator, to its heading when it has one, and the route is finished
//! when the robot is within `goal_tolerance` (and `heading_tolerance`) of it.

use crate::drive::Pose2;
use crate::error::ControlError;
use crate::posture::{PostureController, PostureGains, positive, wrap_angle};

/// A point of a route, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// Required heading on arrival, rad; only the last waypoint's is used.
    pub heading: Option<f64>,
}

impl Waypoint {
    /// A waypoint without a required heading.
    pub fn new(x: f64, y: f64) -> Self {
        Self {
            x,
            y,
            heading: None,
        }
    }

    /// A waypoint with a required heading (rad).
    pub fn with_heading(x: f64, y: f64, heading: f64) -> Self {
        Self {
            x,
            y,
            heading: Some(heading),
        }
    }
}

/// Parameters of the [`WaypointFollower`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FollowerConfig {
    /// Speed between waypoints, m/s.
    pub cruise_speed: f64,
    /// Largest |omega|, rad/s.
    pub max_angular_speed: f64,
    /// Heading gain toward intermediate waypoints, 1/s.
    pub heading_gain: f64,
    /// An intermediate waypoint counts as passed inside this distance, m.
    pub pass_radius: f64,
    /// Arrival tolerance on the last waypoint's position, m.
    pub goal_tolerance: f64,
    /// Arrival tolerance on the last waypoint's heading, rad.
    pub heading_tolerance: f64,
    /// Gains of the posture regulator used on the last waypoint.
    pub gains: PostureGains,
}

impl Default for FollowerConfig {
    fn default() -> Self {
        Self {
            cruise_speed: 0.3,
            max_angular_speed: 0.6,
            heading_gain: 1.5,
            pass_radius: 0.25,
            goal_tolerance: 0.01,
            heading_tolerance: 1f64.to_radians(),
            gains: PostureGains::default(),
        }
    }
}

/// What the follower asks the robot to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FollowerCommand {
    /// Drive with `v` (m/s) and `omega` (rad/s) toward waypoint `target`.
    Drive {
        /// Linear speed, m/s.
        v: f64,
        /// Angular speed, rad/s.
        omega: f64,
        /// Index of the waypoint being approached.
        target: usize,
    },
    /// The last waypoint is reached: stop.
    Arrived,
    /// The pose given is NaN or infinite: stop until a usable pose comes (the follower's
    /// progress along the route is kept).
    NoPose,
}

/// Follows a route of waypoints one after the other.
#[derive(Debug, Clone, PartialEq)]
pub struct WaypointFollower {
    route: Vec<Waypoint>,
    target: usize,
    config: FollowerConfig,
    regulator: PostureController,
    arrived: bool,
}

impl WaypointFollower {
    /// A follower of `route` (at least one waypoint, finite coordinates).
    pub fn new(route: Vec<Waypoint>, config: FollowerConfig) -> Result<Self, ControlError> {
        if route.is_empty() {
            return Err(ControlError::EmptyRoute);
        }
        if let Some(index) = route.iter().position(|w| {
            !(w.x.is_finite() && w.y.is_finite() && w.heading.is_none_or(f64::is_finite))
        }) {
            return Err(ControlError::NonFiniteWaypoint { index });
        }
        positive("cruise_speed", config.cruise_speed)?;
        positive("heading_gain", config.heading_gain)?;
        positive("pass_radius", config.pass_radius)?;
        positive("goal_tolerance", config.goal_tolerance)?;
        positive("heading_tolerance", config.heading_tolerance)?;
        let regulator =
            PostureController::new(config.gains, config.cruise_speed, config.max_angular_speed)?;
        Ok(Self {
            route,
            target: 0,
            config,
            regulator,
            arrived: false,
        })
    }

    /// Index of the waypoint being approached.
    pub fn target(&self) -> usize {
        self.target
    }

    /// Whether the last waypoint has been reached.
    pub fn is_finished(&self) -> bool {
        self.arrived
    }

    /// The route.
    pub fn route(&self) -> &[Waypoint] {
        &self.route
    }

    /// The command for the robot at `pose`; advances along the route as waypoints are passed.
    /// A NaN or infinite pose gives [`FollowerCommand::NoPose`], not NaN speeds.
    pub fn command(&mut self, pose: &Pose2) -> FollowerCommand {
        if !pose.is_finite() {
            return FollowerCommand::NoPose;
        }
        let last = self.route.len() - 1;
        while self.target < last && self.distance_to(self.target, pose) < self.config.pass_radius {
            self.target += 1;
        }
        let goal = self.route[self.target];
        if self.target < last {
            let bearing = wrap_angle((goal.y - pose.y).atan2(goal.x - pose.x) - pose.yaw);
            let omega = (self.config.heading_gain * bearing).clamp(
                -self.config.max_angular_speed,
                self.config.max_angular_speed,
            );
            let v = self.config.cruise_speed * bearing.cos().max(0.0);
            return FollowerCommand::Drive {
                v,
                omega,
                target: self.target,
            };
        }
        let heading_error = goal.heading.map(|h| wrap_angle(pose.yaw - h).abs());
        if self.arrived
            || (self.distance_to(last, pose) < self.config.goal_tolerance
                && heading_error.is_none_or(|e| e < self.config.heading_tolerance))
        {
            self.arrived = true;
            return FollowerCommand::Arrived;
        }
        // Without a required heading, approach along the line of sight from where the robot is.
        let heading = goal
            .heading
            .unwrap_or_else(|| (goal.y - pose.y).atan2(goal.x - pose.x));
        match self
            .regulator
            .command(pose, &Pose2::new(goal.x, goal.y, heading))
        {
            Ok((v, omega)) => FollowerCommand::Drive {
                v,
                omega,
                target: last,
            },
            // The route's waypoints are finite, so only a non-finite pose is refused (turned
            // away above).
            Err(_) => FollowerCommand::NoPose,
        }
    }

    fn distance_to(&self, index: usize, pose: &Pose2) -> f64 {
        let w = &self.route[index];
        (w.x - pose.x).hypot(w.y - pose.y)
    }
}
