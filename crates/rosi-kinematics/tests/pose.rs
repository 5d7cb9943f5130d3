//! Rigid poses, roll-pitch-yaw and the twist transformation (thesis 3.1-3.2).

use nalgebra::{Matrix3, Rotation3, Vector3};
use proptest::prelude::*;
use rosi_kinematics::{
    Pose, Twist, rotation_angle, rotation_from_rpy, rotation_vector, rpy_from_rotation, skew,
    transform_twist, vee,
};
use std::f64::consts::FRAC_PI_2;

fn rx(a: f64) -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, a.cos(), -a.sin(), 0.0, a.sin(), a.cos())
}
fn ry(a: f64) -> Matrix3<f64> {
    Matrix3::new(a.cos(), 0.0, a.sin(), 0.0, 1.0, 0.0, -a.sin(), 0.0, a.cos())
}
fn rz(a: f64) -> Matrix3<f64> {
    Matrix3::new(a.cos(), -a.sin(), 0.0, a.sin(), a.cos(), 0.0, 0.0, 0.0, 1.0)
}

fn vec3() -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-2.0f64..2.0).prop_map(Vector3::from)
}

/// Rotation angles to test, rad: `angle` and the two ends of `[0, pi]` approached to
/// `10^tiny`, where `log(R)` is hardest.
fn angles_to_pi(angle: f64, tiny: i32) -> [f64; 3] {
    let near = 10f64.powi(tiny);
    [angle, near, std::f64::consts::PI - near]
}

fn pose() -> impl Strategy<Value = Pose> {
    (vec3(), vec3()).prop_map(|(p, r)| Pose::new(p, Rotation3::new(r)))
}

proptest! {
    #[test]
    fn rpy_is_zyx_and_round_trips(roll in -3.1f64..3.1, pitch in -1.5f64..1.5, yaw in -3.1f64..3.1) {
        let r = rotation_from_rpy(roll, pitch, yaw);
        prop_assert!((r.matrix() - rz(yaw) * ry(pitch) * rx(roll)).norm() < 1e-12);
        let back = rpy_from_rotation(&r);
        prop_assert!((back - Vector3::new(roll, pitch, yaw)).norm() < 1e-9);
    }

    #[test]
    fn composition_and_inverse(a in pose(), b in pose(), p in vec3()) {
        let ab = a * b;
        // eq. 3.1 applied twice equals the composed pose.
        prop_assert!((ab.transform_point(&p) - a.transform_point(&b.transform_point(&p))).norm() < 1e-12);
        let id = a * a.inverse();
        prop_assert!(id.translation.norm() < 1e-12);
        prop_assert!((id.rotation.matrix() - Matrix3::identity()).norm() < 1e-12);
        prop_assert!((a.inverse().transform_point(&a.transform_point(&p)) - p).norm() < 1e-12);
        // (ab)^-1 = b^-1 a^-1.
        let lhs = ab.inverse();
        let rhs = b.inverse() * a.inverse();
        prop_assert!((lhs.translation - rhs.translation).norm() < 1e-12);
    }

    /// eq. 3.5 against the finite-difference velocity of a point frame carried by a moving
    /// body that itself moves on the body.
    #[test]
    fn twist_transformation_matches_finite_differences(
        body in pose(), point in pose(),
        v in vec3(), w in vec3(), vr in vec3(), wr in vec3(),
    ) {
        let at = |t: f64| {
            let b = Pose::new(body.translation + v * t, Rotation3::new(w * t) * body.rotation);
            let p = Pose::new(point.translation + vr * t, point.rotation * Rotation3::new(point.rotation.inverse() * wr * t));
            b * p
        };
        // Body twist in I: v and w (w applied on the left, so it is the spatial angular velocity).
        // Relative twist in B: vr, and wr expressed in B.
        let h = 1e-6;
        let (plus, minus) = (at(h), at(-h));
        let v_num = (plus.translation - minus.translation) / (2.0 * h);
        let rdot = (plus.rotation.matrix() - minus.rotation.matrix()) / (2.0 * h);
        let w_num = vee(&(rdot * at(0.0).rotation.matrix().transpose()));
        let t = transform_twist(&body, &Twist::new(v, w), &point, &Twist::new(vr, wr));
        prop_assert!((t.linear - v_num).norm() < 1e-6 * (1.0 + v_num.norm()), "{} vs {}", t.linear, v_num);
        prop_assert!((t.angular - w_num).norm() < 1e-6 * (1.0 + w_num.norm()));
    }

    /// `rotation_angle` and `rotation_vector` invert `Rotation3::new` from 0 to pi.
    #[test]
    fn rotation_angle_and_vector_are_accurate_from_zero_to_pi(axis in vec3(), angle in 0.0f64..std::f64::consts::PI, tiny in -12i32..-1) {
        prop_assume!(axis.norm() > 1e-3);
        let k = axis.normalize();
        for a in angles_to_pi(angle, tiny) {
            let r = Rotation3::new(k * a);
            prop_assert!((rotation_angle(&r) - a).abs() < 1e-12 * (1.0 + a), "{a}: {}", rotation_angle(&r));
            let v = rotation_vector(&r);
            // Near pi the axis is recovered to about the square root of the rounding.
            let tol = if a > 3.0 { 1e-6 } else { 1e-12 * (1.0 + a) };
            prop_assert!((v - k * a).norm() < tol, "{a}: {v} vs {}", k * a);
        }
    }

    #[test]
    fn skew_is_the_cross_product(a in vec3(), b in vec3()) {
        prop_assert!((skew(&a) * b - a.cross(&b)).norm() < 1e-12);
    }
}

#[test]
fn rotation_vector_is_finite_where_rounding_pushes_the_trace_past_3() {
    // A tiny rotation whose diagonal rounded up by one ulp: acos((tr - 1) / 2) is NaN.
    let mut m = Rotation3::new(Vector3::new(0.0, 0.0, 1e-9)).into_inner();
    for i in 0..3 {
        m[(i, i)] = 1.0 + f64::EPSILON;
    }
    let r = Rotation3::from_matrix_unchecked(m);
    assert!(
        r.scaled_axis().x.is_nan() || r.scaled_axis().z.is_nan(),
        "nalgebra's is NaN here"
    );
    let v = rotation_vector(&r);
    assert!((v - Vector3::new(0.0, 0.0, 1e-9)).norm() < 1e-15, "{v}");
}

#[test]
fn rpy_at_gimbal_lock_still_reproduces_the_rotation() {
    let r = rotation_from_rpy(0.3, FRAC_PI_2, -0.4);
    let back = rpy_from_rotation(&r);
    let again = rotation_from_rpy(back.x, back.y, back.z);
    assert!((r.matrix() - again.matrix()).norm() < 1e-9);
}

/// The planar part keeps x, y and the ZYX yaw, whatever the roll and pitch (a robot on a
/// tilted floor still has its heading).
#[test]
fn planar_keeps_position_and_yaw() {
    let pose = Pose::new(
        Vector3::new(1.5, -2.0, 0.3),
        rotation_from_rpy(0.2, -0.3, 2.5),
    );
    let p = pose.planar();
    assert_eq!((p.x, p.y), (1.5, -2.0));
    assert!((p.yaw - 2.5).abs() < 1e-12, "{p:?}");
}
