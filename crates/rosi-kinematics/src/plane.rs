//! The contact plane of the flipper tips (eq. 3.14-3.17).

use crate::contact::ContactPoints;
use crate::error::DegenerateContacts;
use crate::geometry::ModuleId;
use nalgebra::{Unit, Vector3};

/// Below this norm of the raw normal (m^2) the contacts are degenerate.
const DEGENERATE_NORM: f64 = 1e-12;

/// The terrain plane as seen from the body, in base_link.
///
/// `normal` is the unit normal pointing from the plane toward the body side (positive z
/// component); `height` is the signed distance from the base_link origin to the plane along it
/// (positive when the origin is above the plane): every point `x` of the plane satisfies
/// `normal . x = -height` (eq. 3.14 with the REP-103 sign: the thesis' `h_R`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPlane {
    /// Unit normal, base_link, pointing toward the body.
    pub normal: Unit<Vector3<f64>>,
    /// Distance from the base_link origin to the plane, m.
    pub height: f64,
}

/// The raw (un-normalised) normal of the four-contact plane, `(p1 - p4) x (p3 - p2)`:
/// the cross product of the two diagonals front-right/rear-left and front-left/rear-right.
pub(crate) fn diagonal_normal(p: &ContactPoints) -> Vector3<f64> {
    let [fr, rr, fl, rl] = ModuleId::ALL.map(|m| p[m.index()]);
    (fr - rl).cross(&(fl - rr))
}

impl ContactPlane {
    /// The plane of four flipper tips (module order).
    ///
    /// With four independent flippers the tips are generally not coplanar. The plane used is
    /// the one through their centroid parallel to both diagonals (front-right to rear-left and
    /// front-left to rear-right): the four tips then lie at the same distance from it, two above
    /// and two below, so no flipper is favoured, and when the tips are coplanar (paired front
    /// and rear angles, or any flat support) it is exactly their plane, as eq. 3.15 gives.
    pub fn from_contacts(p: &ContactPoints) -> Result<ContactPlane, DegenerateContacts> {
        let n = diagonal_normal(p);
        let centroid = (p[0] + p[1] + p[2] + p[3]) / 4.0;
        Self::from_normal_through(n, &centroid)
    }

    /// The plane of three contact points (eq. 3.15, `n = (p_b - p_c) x (p_a - p_b)`, oriented
    /// toward the body).
    pub fn from_three_points(
        a: &Vector3<f64>,
        b: &Vector3<f64>,
        c: &Vector3<f64>,
    ) -> Result<ContactPlane, DegenerateContacts> {
        Self::from_normal_through((b - c).cross(&(a - b)), a)
    }

    /// The plane with raw normal `n` (either orientation) through `point`.
    pub(crate) fn from_normal_through(
        n: Vector3<f64>,
        point: &Vector3<f64>,
    ) -> Result<ContactPlane, DegenerateContacts> {
        let norm = n.norm();
        if norm.is_nan() || norm <= DEGENERATE_NORM {
            return Err(DegenerateContacts { normal_norm: norm });
        }
        let n = if n.z < 0.0 { -n } else { n };
        let normal = Unit::new_unchecked(n / norm);
        Ok(ContactPlane {
            normal,
            height: -normal.dot(point),
        })
    }

    /// Signed distance of `x` (base_link) above the plane, m.
    pub fn distance(&self, x: &Vector3<f64>) -> f64 {
        self.normal.dot(x) + self.height
    }

    /// The position of the plane's foot point seen from the body, `p_plane^R = -h n` (eq. 3.17).
    pub fn origin(&self) -> Vector3<f64> {
        -self.height * self.normal.into_inner()
    }
}
