//! Posture regulation of the unicycle in polar coordinates (thesis 3.6.2, after Siegwart et al.).
//!
//! With the goal frame G and the robot at `(dx, dy)` from it, heading `theta` relative to G:
//! `rho = |(dx, dy)|`, `alpha = -theta + atan2(-dy, -dx)` (bearing of the goal seen from the
//! robot), `beta = -theta - alpha` (eq. 3.34-3.35). The kinematics are (eq. 3.36, corrected:
//! the third row is `[-sin(alpha)/rho, 0]`, not `rho/sin(alpha)`):
//! `rho_dot = -cos(alpha) v`, `alpha_dot = sin(alpha)/rho v - omega`,
//! `beta_dot = -sin(alpha)/rho v`. The law `v = k_rho rho`, `omega = k_alpha alpha + k_beta beta`
//! (eq. 3.37) is locally exponentially stable when `k_rho > 0`, `k_beta < 0` and
//! `k_alpha - k_rho > 0` (eq. 3.39). When the goal lies behind the robot (`|alpha| > pi/2`) the
//! robot drives backward: the same law in the frame of the reversed robot, so it never turns
//! around on the spot. All angles are kept in (-pi, pi].

use crate::drive::Pose2;
use crate::error::ControlError;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// `a` wrapped into (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    let w = a.rem_euclid(TAU);
    if w > PI { w - TAU } else { w }
}

/// Gains of the polar posture regulator, checked against the stability conditions (eq. 3.39).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PostureGains {
    k_rho: f64,
    k_alpha: f64,
    k_beta: f64,
}

impl PostureGains {
    /// Gains `k_rho`, `k_alpha`, `k_beta` (1/s); an error names the violated condition.
    pub fn new(k_rho: f64, k_alpha: f64, k_beta: f64) -> Result<Self, ControlError> {
        let fail = |condition| ControlError::UnstableGains {
            condition,
            k_rho,
            k_alpha,
            k_beta,
        };
        if !(k_rho > 0.0 && k_rho.is_finite()) {
            return Err(fail("k_rho > 0"));
        }
        if !(k_beta < 0.0 && k_beta.is_finite()) {
            return Err(fail("k_beta < 0"));
        }
        if !(k_alpha - k_rho > 0.0 && k_alpha.is_finite()) {
            return Err(fail("k_alpha - k_rho > 0"));
        }
        Ok(Self {
            k_rho,
            k_alpha,
            k_beta,
        })
    }

    /// Distance gain, 1/s.
    pub fn k_rho(&self) -> f64 {
        self.k_rho
    }
    /// Bearing gain, 1/s.
    pub fn k_alpha(&self) -> f64 {
        self.k_alpha
    }
    /// Goal-heading gain, 1/s.
    pub fn k_beta(&self) -> f64 {
        self.k_beta
    }
}

impl Default for PostureGains {
    /// Gains for ROSI's speeds: `k_rho = 0.3`, `k_alpha = 0.8`, `k_beta = -0.15` (1/s). They also
    /// meet Siegwart's strong stability condition `k_alpha + 5/3 k_beta - 2/pi k_rho > 0`.
    fn default() -> Self {
        Self {
            k_rho: 0.3,
            k_alpha: 0.8,
            k_beta: -0.15,
        }
    }
}

/// Polar coordinates of the robot relative to a goal (eq. 3.35), rad and m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolarError {
    /// Distance to the goal, m.
    pub rho: f64,
    /// Bearing of the goal relative to the robot's (possibly reversed) heading, rad.
    pub alpha: f64,
    /// Goal heading relative to the line of sight, rad.
    pub beta: f64,
    /// Whether the robot drives backward to reach the goal.
    pub reverse: bool,
}

impl PolarError {
    /// The polar error of `pose` relative to `goal`.
    pub fn between(pose: &Pose2, goal: &Pose2) -> Self {
        let (s, c) = goal.yaw.sin_cos();
        let (ex, ey) = (pose.x - goal.x, pose.y - goal.y);
        // Robot position and heading in the goal frame.
        let (dx, dy) = (c * ex + s * ey, -s * ex + c * ey);
        let theta = wrap_angle(pose.yaw - goal.yaw);
        let rho = dx.hypot(dy);
        let bearing = (-dy).atan2(-dx);
        let alpha = wrap_angle(bearing - theta);
        if alpha.abs() <= FRAC_PI_2 {
            PolarError {
                rho,
                alpha,
                beta: wrap_angle(-theta - alpha),
                reverse: false,
            }
        } else {
            // The reversed robot has heading theta + pi and must end at heading pi.
            let alpha = wrap_angle(bearing - theta - PI);
            PolarError {
                rho,
                alpha,
                beta: wrap_angle(-theta - alpha),
                reverse: true,
            }
        }
    }
}

/// The polar posture regulator with speed limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PostureController {
    /// Gains.
    pub gains: PostureGains,
    /// Largest |v|, m/s.
    pub max_linear_speed: f64,
    /// Largest |omega|, rad/s.
    pub max_angular_speed: f64,
}

impl PostureController {
    /// A regulator; the speed limits must be positive.
    pub fn new(
        gains: PostureGains,
        max_linear_speed: f64,
        max_angular_speed: f64,
    ) -> Result<Self, ControlError> {
        positive("max_linear_speed", max_linear_speed)?;
        positive("max_angular_speed", max_angular_speed)?;
        Ok(Self {
            gains,
            max_linear_speed,
            max_angular_speed,
        })
    }

    /// The command `(v, omega)` (m/s, rad/s) that drives `pose` toward `goal`. When a limit is
    /// reached both speeds are scaled by the same factor, which keeps the path's curvature.
    /// A NaN or infinite pose or goal is refused ([`ControlError::NonFinitePose`]).
    pub fn command(&self, pose: &Pose2, goal: &Pose2) -> Result<(f64, f64), ControlError> {
        for (which, p) in [("pose", pose), ("goal", goal)] {
            if !p.is_finite() {
                return Err(ControlError::NonFinitePose {
                    which,
                    x: p.x,
                    y: p.y,
                    yaw: p.yaw,
                });
            }
        }
        let e = PolarError::between(pose, goal);
        let g = &self.gains;
        let v = g.k_rho * e.rho;
        let omega = g.k_alpha * e.alpha + g.k_beta * e.beta;
        let scale = (v.abs() / self.max_linear_speed)
            .max(omega.abs() / self.max_angular_speed)
            .max(1.0);
        let v = if e.reverse { -v } else { v };
        Ok((v / scale, omega / scale))
    }
}

/// Checks that a named parameter is positive and finite.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, ControlError> {
    if value > 0.0 && value.is_finite() {
        Ok(value)
    } else {
        Err(ControlError::NonPositive { name, value })
    }
}
