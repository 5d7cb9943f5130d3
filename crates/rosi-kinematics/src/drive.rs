//! Wheeled-mode drive kinematics (thesis 3.6.1): the unicycle, the differential drive and the
//! skid-steer ICR model of ROSI.

use crate::geometry::{ModuleId, RobotGeometry, SkidSteerParams};
use crate::posture::wrap_angle;

/// Planar pose of the robot: position (m) and heading (rad, about z, in (-pi, pi]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose2 {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// Heading, rad.
    pub yaw: f64,
}

impl Pose2 {
    /// A planar pose.
    pub fn new(x: f64, y: f64, yaw: f64) -> Self {
        Self { x, y, yaw }
    }

    /// `true` when no coordinate is NaN or infinite: a pose a controller or an odometry can
    /// use.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.yaw.is_finite()
    }

    /// Integrates the unicycle `x_dot = v cos(yaw)`, `y_dot = v sin(yaw)`, `yaw_dot = omega`
    /// (eq. 3.32) over `dt` seconds at constant `v` (m/s) and `omega` (rad/s), exactly (along
    /// the circular arc).
    pub fn integrate(&self, v: f64, omega: f64, dt: f64) -> Pose2 {
        let dyaw = omega * dt;
        let half = 0.5 * dyaw;
        // Chord of the arc: length v dt sinc(dyaw / 2), direction yaw + dyaw / 2.
        let sinc = if half.abs() < 1e-4 {
            1.0 - half * half / 6.0
        } else {
            half.sin() / half
        };
        let chord = v * dt * sinc;
        let mid = self.yaw + half;
        let (dx, dy) = (chord * mid.cos(), chord * mid.sin());
        Pose2::new(self.x + dx, self.y + dy, wrap_angle(self.yaw + dyaw))
    }
}

/// Speeds of the right and left wheels, rad/s (positive drives the robot forward).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SideSpeeds {
    /// Right side (modules 1 and 2), rad/s.
    pub right: f64,
    /// Left side (modules 3 and 4), rad/s.
    pub left: f64,
}

impl SideSpeeds {
    /// Per-module wheel speeds in [`ModuleId::ALL`] order: each module gets its side's speed.
    pub fn per_module(&self) -> [f64; 4] {
        ModuleId::ALL.map(|m| if m.is_left() { self.left } else { self.right })
    }

    /// The side speeds of per-module wheel speeds in [`ModuleId::ALL`] order (encoder
    /// readings): the mean of each side's two modules.
    pub fn from_modules(speeds: [f64; 4]) -> Self {
        let side = |left: bool| {
            ModuleId::ALL
                .iter()
                .zip(speeds)
                .filter(|(m, _)| m.is_left() == left)
                .map(|(_, w)| 0.5 * w)
                .sum()
        };
        Self {
            right: side(false),
            left: side(true),
        }
    }
}

/// Ideal differential drive (eq. 3.33): `v = r (w_r + w_l) / 2`, `omega = r (w_r - w_l) / b`,
/// with wheel radius `r` and distance `b` between the wheel centres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DifferentialDrive {
    /// Wheel radius, m.
    pub wheel_radius: f64,
    /// Distance between left and right wheel centres, m.
    pub track_width: f64,
}

impl DifferentialDrive {
    /// The ideal drive of `geometry` (its wheel radius and track width).
    pub fn from_geometry(geometry: &RobotGeometry) -> Self {
        Self {
            wheel_radius: geometry.wheel_radius,
            track_width: geometry.track_width(),
        }
    }

    /// Body velocity `(v, omega)` (m/s, rad/s) from wheel speeds.
    pub fn body_velocity(&self, w: SideSpeeds) -> (f64, f64) {
        let r = self.wheel_radius;
        (
            r * (w.right + w.left) / 2.0,
            r * (w.right - w.left) / self.track_width,
        )
    }

    /// Wheel speeds from the body velocity `(v, omega)` (m/s, rad/s).
    pub fn wheel_speeds(&self, v: f64, omega: f64) -> SideSpeeds {
        let r = self.wheel_radius;
        let half = omega * self.track_width / 2.0;
        SideSpeeds {
            right: (v + half) / r,
            left: (v - half) / r,
        }
    }
}

/// Skid-steer ICR model of ROSI (ROSI challenge scripts):
/// `v = lambda r (w_r + w_l) / 2`, `omega = lambda r (w_r - w_l) / (2 y_icr)`,
/// with effective wheel radius `r`. It accounts for the slip of skid steering: turning takes a
/// larger wheel speed difference than an ideal drive of the same track would need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkidSteer {
    /// Model parameters.
    pub params: SkidSteerParams,
}

impl SkidSteer {
    /// The skid-steer model of `geometry`.
    pub fn from_geometry(geometry: &RobotGeometry) -> Self {
        Self {
            params: geometry.drive,
        }
    }

    /// Body velocity `(v, omega)` (m/s, rad/s) from wheel speeds.
    pub fn body_velocity(&self, w: SideSpeeds) -> (f64, f64) {
        let k = self.params.lambda * self.params.effective_wheel_radius;
        (
            k * (w.right + w.left) / 2.0,
            k * (w.right - w.left) / (2.0 * self.params.y_icr),
        )
    }

    /// Wheel speeds from the body velocity `(v, omega)` (m/s, rad/s).
    pub fn wheel_speeds(&self, v: f64, omega: f64) -> SideSpeeds {
        let k = self.params.lambda * self.params.effective_wheel_radius;
        let turn = omega * self.params.y_icr;
        SideSpeeds {
            right: (v + turn) / k,
            left: (v - turn) / k,
        }
    }
}
