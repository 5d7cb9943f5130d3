//! Height and orientation mobility (thesis 3.4-3.5) and their Jacobians.

use crate::contact::{FlipperAngles, FlipperKinematics};
use crate::error::DegenerateContacts;
use crate::geometry::ModuleId;
use crate::plane::{ContactPlane, diagonal_normal};
use crate::rotation::rotation_between;
use nalgebra::{Matrix3x4, Rotation3, RowVector2, RowVector4, Vector3};

/// Height and orientation of the body relative to the contact plane, with their Jacobians with
/// respect to the four flipper angles (module order). All vectors in base_link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mobility {
    /// The contact plane (see [`ContactPlane::from_contacts`]).
    pub plane: ContactPlane,
    /// `dh/dtheta`, m/rad: the height mobility Jacobian (eq. 3.20, full derivative).
    pub height_jacobian: RowVector4<f64>,
    /// `dn/dtheta` of the unit normal, 1/rad (the corrected eq. 3.21, in the form of eq. 3.26).
    pub normal_jacobian: Matrix3x4<f64>,
    /// `J_omega`, with `omega = J_omega theta_dot` the angular velocity of the body relative to
    /// the contact plane, base_link, rad/s per rad/s (eq. 3.26 corrected): the minimal-norm
    /// rotation rate `omega = n_dot x n` that turns the normal as the flippers move.
    pub orientation_jacobian: Matrix3x4<f64>,
}

impl Mobility {
    /// Distance from the base_link origin to the contact plane, m (the height mobility f_h).
    pub fn height(&self) -> f64 {
        self.plane.height
    }

    /// Pitch of the body relative to the contact plane, rad (REP 103: positive nose down):
    /// `-asin(n_x)`, the ZYX pitch of [`Mobility::body_rotation`].
    pub fn pitch(&self) -> f64 {
        -self.plane.normal.x.clamp(-1.0, 1.0).asin()
    }

    /// `d pitch / d theta`, rad/rad.
    pub fn pitch_jacobian(&self) -> RowVector4<f64> {
        let nx = self.plane.normal.x;
        -self.normal_jacobian.row(0) / (1.0 - nx * nx).sqrt()
    }

    /// Roll of the body relative to the contact plane, rad (positive: left side up):
    /// `atan2(n_y, n_z)`, the ZYX roll of [`Mobility::body_rotation`].
    pub fn roll(&self) -> f64 {
        self.plane.normal.y.atan2(self.plane.normal.z)
    }

    /// `d roll / d theta`, rad/rad.
    pub fn roll_jacobian(&self) -> RowVector4<f64> {
        let n = &self.plane.normal;
        (self.normal_jacobian.row(1) * n.z - self.normal_jacobian.row(2) * n.y)
            / (n.y * n.y + n.z * n.z)
    }

    /// Rotation `R_R^plane` of the body relative to the plane (eq. 3.25): the smallest rotation
    /// taking the plane normal (base_link) to the plane frame's z axis. It maps base_link
    /// coordinates to plane-frame coordinates. Its rotation about the normal (heading) is not
    /// fixed by the contacts; this choice has none.
    pub fn body_rotation(&self) -> Rotation3<f64> {
        rotation_between(&self.plane.normal, &Vector3::z_axis())
    }
}

impl FlipperKinematics {
    /// The contact plane of the four tips at `theta`.
    pub fn plane(&self, theta: &FlipperAngles) -> Result<ContactPlane, DegenerateContacts> {
        ContactPlane::from_contacts(&self.contacts(theta).0)
    }

    /// Height mobility f_h: distance from the base_link origin to the contact plane, m (eq. 3.19).
    pub fn height(&self, theta: &FlipperAngles) -> Result<f64, DegenerateContacts> {
        Ok(self.plane(theta)?.height)
    }

    /// Height, orientation and all their Jacobians at `theta` in one pass.
    ///
    /// With `n = (p1 - p4) x (p3 - p2)`, `c` the centroid of the tips and `p_i'` the tip
    /// velocities per unit joint rate: `dn/dtheta_1 = p1' x (p3 - p2)`,
    /// `dn/dtheta_4 = -p4' x (p3 - p2)`, `dn/dtheta_3 = (p1 - p4) x p3'`,
    /// `dn/dtheta_2 = -(p1 - p4) x p2'`; `d(n/|n|) = (I - n n^T / |n|^2) dn / |n|`
    /// (eq. 3.26); `h = -n^ . c` so `dh/dtheta_i = -(dn^/dtheta_i) . c - n^ . p_i' / 4`.
    pub fn evaluate(&self, theta: &FlipperAngles) -> Result<Mobility, DegenerateContacts> {
        let (p, dp) = self.contacts(theta);
        let raw = diagonal_normal(&p);
        let centroid = (p[0] + p[1] + p[2] + p[3]) * 0.25;
        let plane = ContactPlane::from_normal_through(raw, &centroid)?;
        // The plane's normal is `raw` or `-raw` (oriented toward the body), normalised.
        let scale = if raw.z < 0.0 { -1.0 } else { 1.0 } / raw.norm();
        let [fr, rr, fl, rl] = ModuleId::ALL.map(ModuleId::index);
        let e1 = p[fr] - p[rl];
        let e2 = p[fl] - p[rr];
        let mut dn = Matrix3x4::zeros();
        dn.set_column(fr, &(dp[fr].cross(&e2) * scale));
        dn.set_column(rl, &(-dp[rl].cross(&e2) * scale));
        dn.set_column(fl, &(e1.cross(&dp[fl]) * scale));
        dn.set_column(rr, &(-e1.cross(&dp[rr]) * scale));
        let n = plane.normal.into_inner();
        // (I - n n^T) dn, without forming the projector.
        let normal_jacobian = dn - n * (n.transpose() * dn);
        let mut height_jacobian = -(centroid.transpose() * normal_jacobian);
        for i in 0..4 {
            height_jacobian[i] -= 0.25 * n.dot(&dp[i]);
        }
        // omega = n_dot x n for every column.
        let orientation_jacobian = -crate::pose::skew(&n) * normal_jacobian;
        Ok(Mobility {
            plane,
            height_jacobian,
            normal_jacobian,
            orientation_jacobian,
        })
    }

    /// The paired layout of the thesis: both front flippers at `theta_front`, both rear ones at
    /// `theta_rear` (the four tips are then coplanar). Returns the height f_h (m, eq. 3.19) and
    /// its Jacobian `[dh/dtheta_f, dh/dtheta_r]` (m/rad), in closed form.
    ///
    /// In the x-z plane of the body, with the front tip `(x_f, z_f)` and the rear tip
    /// `(x_r, z_r)`: `h = (x_r z_f - x_f z_r) / D`, `D = |(x_f - x_r, z_f - z_r)|`. With the
    /// pivots at z = 0 this is the thesis' eq. 3.19,
    /// `h = d [L/2 (sin theta_f + sin theta_r) + d sin(theta_f + theta_r)] / D`.
    /// The thesis' printed derivative keeps only the numerator's; the one here also
    /// differentiates D. The front-right and rear-right modules supply the geometry (ROSI is
    /// left/right symmetric).
    pub fn paired_height(&self, theta_front: f64, theta_rear: f64) -> (f64, RowVector2<f64>) {
        let (f, df) = self.tip(ModuleId::FrontRight, theta_front);
        let (r, dr) = self.tip(ModuleId::RearRight, theta_rear);
        let (dx, dz) = (f.x - r.x, f.z - r.z);
        // The normal (-dz, dx) / D points toward the body while the front tip is ahead of the
        // rear one; past that (crossed arms) it is flipped, as in `ContactPlane`.
        let s = if dx < 0.0 { -1.0 } else { 1.0 };
        let num = s * (r.x * f.z - f.x * r.z);
        let den = dx.hypot(dz);
        let h = num / den;
        let dnum_f = s * (r.x * df.z - df.x * r.z);
        let dnum_r = s * (dr.x * f.z - f.x * dr.z);
        let dden_f = (dx * df.x + dz * df.z) / den;
        let dden_r = -(dx * dr.x + dz * dr.z) / den;
        let jac = RowVector2::new((dnum_f - h * dden_f) / den, (dnum_r - h * dden_r) / den);
        (h, jac)
    }
}
