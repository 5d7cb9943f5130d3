//! Conversions between the framework's nalgebra `f64` types and rapier's glam `f32` types.

use nalgebra::{Quaternion, Rotation3, UnitQuaternion, Vector3};
use rapier3d::math::{Pose as RPose, Rotation, Vector};
use rosi_kinematics::Pose;

/// A nalgebra vector as a rapier vector.
pub(crate) fn vec_to_rapier(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// A rapier vector as a nalgebra vector.
pub(crate) fn vec_from_rapier(v: Vector) -> Vector3<f64> {
    Vector3::new(f64::from(v.x), f64::from(v.y), f64::from(v.z))
}

/// A rotation matrix as a rapier quaternion.
pub(crate) fn rot_to_rapier(r: &Rotation3<f64>) -> Rotation {
    let q = UnitQuaternion::from_rotation_matrix(r);
    Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize()
}

/// A rapier quaternion as a rotation matrix.
pub(crate) fn rot_from_rapier(q: &Rotation) -> Rotation3<f64> {
    let q = Quaternion::new(
        f64::from(q.w),
        f64::from(q.x),
        f64::from(q.y),
        f64::from(q.z),
    );
    UnitQuaternion::from_quaternion(q).to_rotation_matrix()
}

/// A framework pose as a rapier pose.
pub(crate) fn pose_to_rapier(p: &Pose) -> RPose {
    RPose::from_parts(vec_to_rapier(&p.translation), rot_to_rapier(&p.rotation))
}

/// A rapier pose as a framework pose.
pub(crate) fn pose_from_rapier(p: &RPose) -> Pose {
    Pose::new(vec_from_rapier(p.translation), rot_from_rapier(&p.rotation))
}
