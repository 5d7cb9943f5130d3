//! Planar rigid-motion helpers on [`Pose2`] (x, y in m; yaw in rad).

use nalgebra::{Point2, Rotation3, Vector2, Vector3};
use rosi_kinematics::{Pose, Pose2, wrap_angle};

/// `a * b`: the pose `b`, given in the frame of `a`, expressed in the parent of `a`.
pub fn compose(a: &Pose2, b: &Pose2) -> Pose2 {
    let origin = transform(a, &Point2::new(b.x, b.y));
    Pose2::new(origin.x, origin.y, wrap_angle(a.yaw + b.yaw))
}

/// The inverse pose.
pub fn inverse(a: &Pose2) -> Pose2 {
    let (s, c) = a.yaw.sin_cos();
    Pose2::new(-c * a.x - s * a.y, s * a.x - c * a.y, wrap_angle(-a.yaw))
}

/// `inverse(a) * b`: the pose `b` expressed in the frame of `a`.
pub fn between(a: &Pose2, b: &Pose2) -> Pose2 {
    compose(&inverse(a), b)
}

/// The motion from `a` to `b` of a frame mounted at `offset` (m, no rotation) on the body
/// whose poses `a` and `b` are: `between(a * l, b * l)` with `l` the mounting. In a turn a
/// frame ahead of the body's turning centre (a laser ahead of the wheels') also moves sideways.
pub fn between_mounted(a: &Pose2, b: &Pose2, offset: &Vector2<f64>) -> Pose2 {
    let mount = Pose2::new(offset.x, offset.y, 0.0);
    between(&compose(a, &mount), &compose(b, &mount))
}

/// Coordinates in the parent frame of a point given in the frame of `a`.
pub fn transform(a: &Pose2, p: &Point2<f64>) -> Point2<f64> {
    Placement::new(a).apply(p)
}

/// The map of a pose's frame to its parent's, for mapping many points by one pose: its sine
/// and cosine are computed once, where [`transform`] computes them for each point.
///
/// Not nalgebra's `Isometry2`, which sums the same terms in another order: the odometry's
/// figures on the real logs are those of this rounding (a change in the last bit of a point
/// changes which cell it falls in, and so, now and then, a match).
#[derive(Clone, Copy, Debug)]
pub struct Placement {
    /// The pose's origin in the parent frame, m.
    origin: Point2<f64>,
    /// Sine and cosine of its heading.
    sin: f64,
    cos: f64,
}

impl Placement {
    /// The map of `a`'s frame to its parent's.
    pub fn new(a: &Pose2) -> Self {
        let (sin, cos) = a.yaw.sin_cos();
        Self {
            origin: Point2::new(a.x, a.y),
            sin,
            cos,
        }
    }

    /// Coordinates in the parent frame of a point `p` given in the pose's frame.
    pub fn apply(&self, p: &Point2<f64>) -> Point2<f64> {
        let (o, s, c) = (&self.origin, self.sin, self.cos);
        Point2::new(o.x + c * p.x - s * p.y, o.y + s * p.x + c * p.y)
    }
}

/// Rotates a free vector by the heading of `a`.
pub fn rotate(a: &Pose2, v: &Vector2<f64>) -> Vector2<f64> {
    let (s, c) = a.yaw.sin_cos();
    Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// The planar pose as a 3D pose (z = 0, roll = pitch = 0).
pub fn to_pose(a: &Pose2) -> Pose {
    Pose::new(
        Vector3::new(a.x, a.y, 0.0),
        Rotation3::from_axis_angle(&Vector3::z_axis(), a.yaw),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compose_and_inverse_agree_with_3d_poses() {
        let a = Pose2::new(1.0, -2.0, 0.7);
        let b = Pose2::new(-0.3, 0.5, -2.9);
        let ab = to_pose(&compose(&a, &b));
        let ab3 = to_pose(&a).compose(&to_pose(&b));
        assert!((ab.translation - ab3.translation).norm() < 1e-12);
        assert!(ab.rotation.angle_to(&ab3.rotation) < 1e-12);
        let id = compose(&a, &inverse(&a));
        assert!(id.x.abs() < 1e-12 && id.y.abs() < 1e-12 && id.yaw.abs() < 1e-12);
        let p = transform(&a, &Point2::new(0.2, 0.3));
        let p3 = to_pose(&a).transform_point(&Vector3::new(0.2, 0.3, 0.0));
        assert!((p.x - p3.x).abs() < 1e-12 && (p.y - p3.y).abs() < 1e-12);
    }

    /// The mounted frame's motion is the body's conjugated by the mounting, `l^-1 (a^-1 b) l`;
    /// in a pure turn about the body's origin the frame 0.1 m ahead moves sideways by
    /// `0.1 sin(turn)` and back by `0.1 (1 - cos(turn))`.
    #[test]
    fn a_mounted_frame_moves_as_the_body_conjugated() {
        let (a, b) = (Pose2::new(1.0, -2.0, 0.7), Pose2::new(1.4, -1.7, 1.2));
        let offset = Vector2::new(0.1, -0.02);
        let l = Pose2::new(offset.x, offset.y, 0.0);
        let expected = compose(&compose(&inverse(&l), &between(&a, &b)), &l);
        let d = between_mounted(&a, &b, &offset);
        assert!((d.x - expected.x).abs() < 1e-12 && (d.y - expected.y).abs() < 1e-12);
        assert!((d.yaw - expected.yaw).abs() < 1e-12);
        let turn = 0.5;
        let d = between_mounted(
            &Pose2::default(),
            &Pose2::new(0.0, 0.0, turn),
            &Vector2::new(0.1, 0.0),
        );
        assert!((d.y - 0.1 * turn.sin()).abs() < 1e-12, "{d:?}");
        assert!((d.x + 0.1 * (1.0 - turn.cos())).abs() < 1e-12, "{d:?}");
    }
}
