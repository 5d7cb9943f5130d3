//! The rotation between two directions (eq. 3.16 and 3.25).

use crate::pose::skew;
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

/// Below this value of `1 + a.b` the two directions are treated as antiparallel.
const ANTIPARALLEL_EPS: f64 = 1e-12;

/// The smallest rotation `R` with `R a = b`, for unit vectors `a`, `b` (eq. 3.16):
/// `R = I + [v]x + [v]x^2 / (1 + c)` with `v = a x b`, `c = a . b`.
///
/// The formula is singular for antiparallel directions (`c = -1`), where every half turn about
/// an axis perpendicular to `a` is a smallest rotation; there the half turn about the axis
/// `a x e` is returned, with `e` the coordinate axis least aligned with `a`. The map is
/// therefore discontinuous at `c = -1`, as any such map must be.
pub fn rotation_between(a: &Unit<Vector3<f64>>, b: &Unit<Vector3<f64>>) -> Rotation3<f64> {
    let v = a.cross(b);
    let c = a.dot(b);
    if 1.0 + c <= ANTIPARALLEL_EPS {
        let e = least_aligned_axis(a);
        let axis = Unit::new_normalize(a.cross(&e));
        return Rotation3::from_matrix_unchecked(
            2.0 * axis.into_inner() * axis.transpose() - Matrix3::identity(),
        );
    }
    let k = skew(&v);
    Rotation3::from_matrix_unchecked(Matrix3::identity() + k + k * k / (1.0 + c))
}

/// The coordinate axis with the smallest absolute component of `a`.
fn least_aligned_axis(a: &Vector3<f64>) -> Vector3<f64> {
    let i = a.iamin();
    let mut e = Vector3::zeros();
    e[i] = 1.0;
    e
}
