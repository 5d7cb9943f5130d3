//! Flipper contact kinematics (thesis 3.3.1-3.3.2): tip contact points and their Jacobian.

use crate::geometry::{JointLimits, ModuleId, RobotGeometry};
use nalgebra::{SMatrix, Vector3, Vector4};

/// Flipper angles of the four modules, rad, in [`ModuleId::ALL`] order (1 front-right,
/// 2 rear-right, 3 front-left, 4 rear-left), in the convention of the crate docs.
pub type FlipperAngles = Vector4<f64>;

/// The four tip contact points (or their velocities), base_link, in module order.
pub type ContactPoints = [Vector3<f64>; 4];

/// The flipper chains of one robot, prepared for fast evaluation.
///
/// The tip of module i is `p_i(theta_i) = pivot_i + cos(theta_i) a_i + sin(theta_i) (k_i x a_i)`,
/// with `a_i` the arm at angle 0 and `k_i` the joint axis (Rodrigues' formula for `a_i` normal
/// to `k_i`). For ROSI this is `pivot + d (cos theta, 0, -sin theta)` at the front and
/// `pivot + d (-cos theta, 0, -sin theta)` at the rear.
#[derive(Debug, Clone, PartialEq)]
pub struct FlipperKinematics {
    pub(crate) pivots: ContactPoints,
    pub(crate) arms: ContactPoints,
    pub(crate) arm_normals: ContactPoints,
    pub(crate) flipper_length: f64,
    limits: [JointLimits; 4],
}

impl FlipperKinematics {
    /// Prepares the flipper chains of `geometry`.
    pub fn new(geometry: &RobotGeometry) -> Self {
        let m = &geometry.modules;
        Self {
            pivots: m.map(|m| m.pivot),
            arms: m.map(|m| m.arm),
            arm_normals: m.map(|m| m.flipper_axis.cross(&m.arm)),
            flipper_length: geometry.flipper_length,
            limits: m.map(|m| m.flipper_limits),
        }
    }

    /// The same chains with every flipper length scaled by `factor` (model-mismatch studies).
    pub fn with_flipper_length_scaled(&self, factor: f64) -> Self {
        Self {
            arms: self.arms.map(|a| a * factor),
            arm_normals: self.arm_normals.map(|a| a * factor),
            flipper_length: self.flipper_length * factor,
            ..self.clone()
        }
    }

    /// Flipper length d, m.
    pub fn flipper_length(&self) -> f64 {
        self.flipper_length
    }

    /// Joint limits of each flipper, module order.
    pub fn limits(&self) -> &[JointLimits; 4] {
        &self.limits
    }

    /// Whether every angle lies within its joint limits.
    pub fn within_limits(&self, theta: &FlipperAngles) -> bool {
        self.limits
            .iter()
            .zip(theta.iter())
            .all(|(l, &t)| l.contains(t))
    }

    /// Tip contact point of one module in base_link (m, eq. 3.8) and its derivative with
    /// respect to the joint angle (m/rad, eq. 3.13).
    pub fn tip(&self, module: ModuleId, theta: f64) -> (Vector3<f64>, Vector3<f64>) {
        let i = module.index();
        let (s, c) = theta.sin_cos();
        (
            self.pivots[i] + c * self.arms[i] + s * self.arm_normals[i],
            -s * self.arms[i] + c * self.arm_normals[i],
        )
    }

    /// Tip contact point of one module in base_link, m (eq. 3.8).
    pub fn contact_point(&self, module: ModuleId, theta: f64) -> Vector3<f64> {
        self.tip(module, theta).0
    }

    /// Derivative of one tip contact point with respect to its joint angle, m/rad (eq. 3.13).
    pub fn contact_velocity(&self, module: ModuleId, theta: f64) -> Vector3<f64> {
        self.tip(module, theta).1
    }

    /// All four tip contact points and their derivatives with respect to their own angle.
    pub fn contacts(&self, theta: &FlipperAngles) -> (ContactPoints, ContactPoints) {
        let tips = ModuleId::ALL.map(|m| self.tip(m, theta[m.index()]));
        (tips.map(|t| t.0), tips.map(|t| t.1))
    }

    /// The stacked contact Jacobian `J_pf` (12 x 4): `d[p_1; p_2; p_3; p_4]/dt = J_pf theta_dot`.
    /// It is block diagonal: each tip moves only with its own joint.
    pub fn contact_jacobian(&self, theta: &FlipperAngles) -> SMatrix<f64, 12, 4> {
        let (_, dp) = self.contacts(theta);
        let mut j = SMatrix::<f64, 12, 4>::zeros();
        for (i, v) in dp.iter().enumerate() {
            j.fixed_view_mut::<3, 1>(3 * i, i).copy_from(v);
        }
        j
    }
}
