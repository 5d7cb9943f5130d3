//! Rigid poses and twists (thesis 3.1-3.3), in REP-103 frames.
//!
//! A [`Pose`] `x_B^I = (p_B^I, R_B^I)` places frame B in frame I: a point with coordinates
//! `p^B` in B has coordinates `p^I = p_B^I + R_B^I p^B` in I (eq. 3.1), and rotations compose as
//! `R_P^I = R_B^I R_P^B` (eq. 3.2). The inverse is `x_I^B = (-(R_B^I)^T p_B^I, (R_B^I)^T)`
//! (eq. 3.7 as printed writes `p_I^R = -p_R^I`, which drops the rotation).

use nalgebra::{Matrix3, Rotation3, Vector3};
use std::ops::Mul;

/// The skew-symmetric (cross-product) matrix of `v`: `skew(v) * w == v.cross(&w)`.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The vector of the skew-symmetric part of `m` (the inverse of [`skew`]): for an angular
/// velocity, `vee(R_dot R^T)` in the parent frame or `vee(R^T R_dot)` in the body frame.
pub fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) / 2.0
}

/// The angle of a rotation, rad, in [0, pi]: `atan2(|vee(R)|, (tr R - 1) / 2)`, the sine from
/// the skew part and the cosine from the trace. Accurate everywhere, unlike the `acos` of the
/// trace, which loses half the digits near 0 (an error of about 1e-8 rad at the identity).
pub fn rotation_angle(r: &Rotation3<f64>) -> f64 {
    let m = r.matrix();
    vee(m).norm().atan2((m.trace() - 1.0) / 2.0)
}

/// The rotation vector of a rotation (unit axis times angle, rad, angle in [0, pi]): `log(R)`,
/// the inverse of `Rotation3::new`, accurate everywhere. Up to pi/2 it is
/// `vee(R) theta / sin(theta)` with [`rotation_angle`]: finite at the identity, where
/// nalgebra's `scaled_axis` takes the `acos` of a trace that rounding can push past 3 and
/// returns NaN (seen after 1,450 composed odometry poses). Beyond pi/2, where `vee(R)` vanishes
/// with `sin(theta)`, the axis comes from the symmetric part `(R + R^T)/2 - cos(theta) I =
/// (1 - cos(theta)) k k^T` (its largest column), signed by `vee(R)`.
pub fn rotation_vector(r: &Rotation3<f64>) -> Vector3<f64> {
    let m = r.matrix();
    let v = vee(m);
    let sin = v.norm();
    let cos = (m.trace() - 1.0) / 2.0;
    let angle = sin.atan2(cos);
    if angle <= std::f64::consts::FRAC_PI_2 {
        return if sin > 0.0 {
            v * (angle / sin)
        } else {
            Vector3::zeros()
        };
    }
    let b = (m + m.transpose()) / 2.0 - Matrix3::identity() * cos;
    let i = (0..3)
        .max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)]))
        .unwrap_or(0);
    let axis = b.column(i).normalize();
    let sign = if axis.dot(&v) < 0.0 { -1.0 } else { 1.0 };
    axis * (sign * angle)
}

/// The rotation `R = Rz(yaw) Ry(pitch) Rx(roll)` of the roll-pitch-yaw (ZYX) convention, radians.
pub fn rotation_from_rpy(roll: f64, pitch: f64, yaw: f64) -> Rotation3<f64> {
    Rotation3::from_euler_angles(roll, pitch, yaw)
}

/// Roll, pitch and yaw (ZYX) of a rotation, radians; pitch in [-pi/2, pi/2], roll and yaw in
/// (-pi, pi]. At pitch = +-pi/2 (gimbal lock) roll is reported as 0 and yaw carries the rest.
pub fn rpy_from_rotation(r: &Rotation3<f64>) -> Vector3<f64> {
    let (roll, pitch, yaw) = r.euler_angles();
    Vector3::new(roll, pitch, yaw)
}

/// A rigid pose: position (m) and orientation of a frame relative to a parent frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Origin of the frame in the parent frame, m.
    pub translation: Vector3<f64>,
    /// Orientation of the frame relative to the parent: columns are the frame's axes in the parent.
    pub rotation: Rotation3<f64>,
}

impl Default for Pose {
    fn default() -> Self {
        Self::identity()
    }
}

impl Pose {
    /// The identity pose.
    pub fn identity() -> Self {
        Self {
            translation: Vector3::zeros(),
            rotation: Rotation3::identity(),
        }
    }

    /// A pose from a translation and a rotation.
    pub fn new(translation: Vector3<f64>, rotation: Rotation3<f64>) -> Self {
        Self {
            translation,
            rotation,
        }
    }

    /// A pose from a URDF-style `xyz` (m) and `rpy` (rad, ZYX).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Self::new(
            Vector3::from(xyz),
            rotation_from_rpy(rpy[0], rpy[1], rpy[2]),
        )
    }

    /// Roll, pitch, yaw of the orientation (see [`rpy_from_rotation`]).
    pub fn rpy(&self) -> Vector3<f64> {
        rpy_from_rotation(&self.rotation)
    }

    /// The planar part (x, y, yaw) of this pose, for a frame that moves on a plane: the
    /// projection that [`crate::Pose2`] code (skid-steer, 2D odometry) works in.
    pub fn planar(&self) -> crate::Pose2 {
        crate::Pose2::new(self.translation.x, self.translation.y, self.rpy().z)
    }

    /// `self * other`: if `self` is `x_B^I` and `other` is `x_P^B`, the result is `x_P^I`
    /// (eq. 3.1, 3.2, 3.6).
    pub fn compose(&self, other: &Pose) -> Pose {
        Pose {
            translation: self.translation + self.rotation * other.translation,
            rotation: self.rotation * other.rotation,
        }
    }

    /// The inverse pose: `x_I^B` from `x_B^I` (eq. 3.7, corrected).
    pub fn inverse(&self) -> Pose {
        let rt = self.rotation.inverse();
        Pose {
            translation: -(rt * self.translation),
            rotation: rt,
        }
    }

    /// Coordinates in the parent frame of a point given in this frame (eq. 3.1).
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.translation + self.rotation * p
    }

    /// Coordinates in the parent frame of a free vector given in this frame.
    pub fn transform_vector(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * v
    }
}

impl Mul for Pose {
    type Output = Pose;
    fn mul(self, rhs: Pose) -> Pose {
        self.compose(&rhs)
    }
}

/// A twist: linear velocity (m/s) of a frame's origin and angular velocity (rad/s) of the frame,
/// both expressed in the frame named by the context.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Twist {
    /// Linear velocity of the origin, m/s.
    pub linear: Vector3<f64>,
    /// Angular velocity, rad/s.
    pub angular: Vector3<f64>,
}

impl Twist {
    /// A twist from its linear and angular parts.
    pub fn new(linear: Vector3<f64>, angular: Vector3<f64>) -> Self {
        Self { linear, angular }
    }
}

/// The twist of a frame P carried by a moving body B (eq. 3.5).
///
/// * `body`: the pose `x_B^I` of the body,
/// * `body_twist`: the body's twist `(v_B^I, omega_B^I)`, expressed in I,
/// * `point`: the pose `x_P^B` of P in the body frame,
/// * `relative`: P's own twist relative to B, `(v_P^B, omega_P^B)`, expressed in B.
///
/// Returns `(v_P^I, omega_P^I)` expressed in I:
/// `v_P = v_B - (R_B p_P^B) x omega_B + R_B v_P^B` and `omega_P = omega_B + R_B omega_P^B`.
pub fn transform_twist(body: &Pose, body_twist: &Twist, point: &Pose, relative: &Twist) -> Twist {
    let arm = body.rotation * point.translation;
    Twist {
        linear: body_twist.linear
            + body_twist.angular.cross(&arm)
            + body.rotation * relative.linear,
        angular: body_twist.angular + body.rotation * relative.angular,
    }
}
