//! The process model of eq. 4.4 / 5.2: flipper speeds in, body lift (and pitch) out, through the
//! nonlinear contact kinematics of rosi-kinematics.
//!
//! `theta(k+1) = theta(k) + dt u(k)`, `y(k) = lift(theta(k))`, where the lift is the height
//! function of rosi-kinematics measured from its value with every flipper straight up (see the
//! crate docs, "The controlled output").

use crate::error::StepError;
use nalgebra::{Matrix2, Vector2};
use rosi_kinematics::{FlipperAngles, FlipperKinematics, ModuleId, RobotGeometry};
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// Joint-space vector of a layout, rad (or rad/s for speeds). [`Layout::Single`] uses entry 0
/// only (entry 1 is zero); [`Layout::Paired`] holds `[front, rear]`.
pub type Joints = Vector2<f64>;

/// How the controller drives the four flippers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Layout {
    /// The thesis' layout: one command drives all four flippers; one output, the lift.
    #[default]
    Single,
    /// Two commands, the front pair (modules 1, 3) and the rear pair (modules 2, 4); two outputs,
    /// the lift and the body pitch relative to the contact plane (the thesis' future work).
    Paired,
}

impl Layout {
    /// Number of inputs (commands): 1 or 2.
    pub fn inputs(self) -> usize {
        match self {
            Layout::Single => 1,
            Layout::Paired => 2,
        }
    }

    /// Number of controlled outputs: 1 (lift) or 2 (lift, pitch).
    pub fn outputs(self) -> usize {
        self.inputs()
    }
}

/// The outputs and their Jacobian at one joint vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearization {
    /// `[lift (m), pitch (rad)]`. The pitch is only evaluated in [`Layout::Paired`] (else 0).
    pub outputs: Vector2<f64>,
    /// `d outputs / d joints`: row 0 the lift (m/rad), row 1 the pitch (rad/rad); unused rows and
    /// columns are zero.
    pub jacobian: Matrix2<f64>,
}

/// One sample of the process: the measured flipper angles and the outputs computed from them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Measured flipper angles, rad, module order (1 FR, 2 RR, 3 FL, 4 RL), rosi-kinematics
    /// convention.
    pub angles: FlipperAngles,
    /// Measured lift y_p, m (crate docs, "The controlled output").
    pub lift: f64,
    /// Measured body pitch relative to the contact plane, rad (REP 103: positive nose down).
    /// Only used by [`Layout::Paired`].
    pub pitch: f64,
}

impl Measurement {
    /// Returns the name of the first non-finite field, if any.
    pub(crate) fn check_finite(&self) -> Result<(), StepError> {
        if self.angles.iter().any(|a| !a.is_finite()) {
            return Err(StepError::NonFiniteMeasurement { field: "angles" });
        }
        if !self.lift.is_finite() {
            return Err(StepError::NonFiniteMeasurement { field: "lift" });
        }
        if !self.pitch.is_finite() {
            return Err(StepError::NonFiniteMeasurement { field: "pitch" });
        }
        Ok(())
    }
}

/// The process model of one layout on one set of flipper kinematics.
#[derive(Debug, Clone, PartialEq)]
pub struct ProcessModel {
    kinematics: FlipperKinematics,
    layout: Layout,
    /// f_h with every flipper straight up (theta = -pi/2), m: the zero of the lift.
    height_up: f64,
}

impl ProcessModel {
    /// The model of `layout` on `kinematics`.
    pub fn new(kinematics: FlipperKinematics, layout: Layout) -> Self {
        let height_up = kinematics.paired_height(-FRAC_PI_2, -FRAC_PI_2).0;
        Self {
            kinematics,
            layout,
            height_up,
        }
    }

    /// The model of `layout` on ROSI's bundled geometry.
    pub fn rosi(layout: Layout) -> Self {
        Self::new(FlipperKinematics::new(&RobotGeometry::rosi()), layout)
    }

    /// The layout.
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// The flipper kinematics the model is built on.
    pub fn kinematics(&self) -> &FlipperKinematics {
        &self.kinematics
    }

    /// f_h with all four flippers straight up, m: `lift = f_h - height_up()`.
    pub fn height_up(&self) -> f64 {
        self.height_up
    }

    /// The modules driven by each input of the layout.
    fn groups(&self) -> &'static [&'static [ModuleId]] {
        const ALL: &[ModuleId] = &ModuleId::ALL;
        const FRONT: &[ModuleId] = &[ModuleId::FrontRight, ModuleId::FrontLeft];
        const REAR: &[ModuleId] = &[ModuleId::RearRight, ModuleId::RearLeft];
        match self.layout {
            Layout::Single => &[ALL],
            Layout::Paired => &[FRONT, REAR],
        }
    }

    /// The layout's joint vector of four measured angles: the mean angle of each group, rad.
    pub fn joints(&self, angles: &FlipperAngles) -> Joints {
        let mut q = Joints::zeros();
        for (j, group) in self.groups().iter().enumerate() {
            q[j] = group.iter().map(|m| angles[m.index()]).sum::<f64>() / group.len() as f64;
        }
        q
    }

    /// The lowest (`max = false`) or highest (`max = true`) measured angle of each group, rad.
    pub fn joint_extremes(&self, angles: &FlipperAngles, max: bool) -> Joints {
        let mut q = Joints::zeros();
        for (j, group) in self.groups().iter().enumerate() {
            let values = group.iter().map(|m| angles[m.index()]);
            q[j] = if max {
                values.fold(f64::NEG_INFINITY, f64::max)
            } else {
                values.fold(f64::INFINITY, f64::min)
            };
        }
        q
    }

    /// The joint workspace of each input: the intersection of its modules' limits, rad.
    /// Returns `(lower, upper)`.
    pub fn joint_bounds(&self) -> (Joints, Joints) {
        let limits = self.kinematics.limits();
        let mut lower = Joints::zeros();
        let mut upper = Joints::zeros();
        for (j, group) in self.groups().iter().enumerate() {
            lower[j] = group
                .iter()
                .map(|m| limits[m.index()].lower)
                .fold(f64::NEG_INFINITY, f64::max);
            upper[j] = group
                .iter()
                .map(|m| limits[m.index()].upper)
                .fold(f64::INFINITY, f64::min);
        }
        (lower, upper)
    }

    /// The four flipper angles (or speeds) commanded by a joint vector, module order.
    pub fn expand(&self, q: &Joints) -> FlipperAngles {
        let mut out = FlipperAngles::zeros();
        for (j, group) in self.groups().iter().enumerate() {
            for m in group.iter() {
                out[m.index()] = q[j];
            }
        }
        out
    }

    /// Lift, pitch and their Jacobian at the joint vector `q` (closed form, paired tips).
    pub fn evaluate(&self, q: &Joints) -> Linearization {
        let (front, rear) = match self.layout {
            Layout::Single => (q[0], q[0]),
            Layout::Paired => (q[0], q[1]),
        };
        let (h, dh) = self.kinematics.paired_height(front, rear);
        let mut outputs = Vector2::new(h - self.height_up, 0.0);
        let mut jacobian = Matrix2::zeros();
        match self.layout {
            Layout::Single => jacobian[(0, 0)] = dh[0] + dh[1],
            Layout::Paired => {
                jacobian[(0, 0)] = dh[0];
                jacobian[(0, 1)] = dh[1];
                // Pitch of the body relative to the tip plane: atan2(z_f - z_r, x_f - x_r)
                // (positive when the front tips are higher in base_link, i.e. nose down).
                let k = &self.kinematics;
                let f = k.contact_point(ModuleId::FrontRight, front);
                let r = k.contact_point(ModuleId::RearRight, rear);
                let df = k.contact_velocity(ModuleId::FrontRight, front);
                let dr = k.contact_velocity(ModuleId::RearRight, rear);
                let (dx, dz) = (f.x - r.x, f.z - r.z);
                let norm2 = dx * dx + dz * dz;
                outputs[1] = dz.atan2(dx);
                jacobian[(1, 0)] = (dx * df.z - dz * df.x) / norm2;
                jacobian[(1, 1)] = -(dx * dr.z - dz * dr.x) / norm2;
            }
        }
        Linearization { outputs, jacobian }
    }

    /// The measurement of four flipper angles: lift and pitch from the general four-tip contact
    /// plane (so unequal angles within a pair are measured, not averaged).
    pub fn measure(&self, angles: &FlipperAngles) -> Result<Measurement, StepError> {
        if angles.iter().any(|a| !a.is_finite()) {
            return Err(StepError::NonFiniteMeasurement { field: "angles" });
        }
        let mobility = self.kinematics.evaluate(angles)?;
        Ok(Measurement {
            angles: *angles,
            lift: mobility.height() - self.height_up,
            pitch: mobility.pitch(),
        })
    }

    /// The lift of equal flipper angles `theta` on all four modules, m.
    pub fn lift_of_angle(&self, theta: f64) -> f64 {
        self.kinematics.paired_height(theta, theta).0 - self.height_up
    }

    /// The equal flipper angle in `[lower, min(upper, pi/2)]` whose lift is `lift`, rad, or
    /// `None` if no angle of the workspace on the lifting branch reaches it.
    pub fn angle_of_lift(&self, lift: f64) -> Option<f64> {
        let (lower, upper) = self.joint_bounds();
        let (lo, hi) = (lower.min(), upper.max().min(FRAC_PI_2));
        let g = |t: f64| self.lift_of_angle(t) - lift;
        let (mut a, mut b) = (lo, hi);
        if g(a) > 0.0 || g(b) < 0.0 {
            return None;
        }
        // The lift increases monotonically up to pi/2: bisection.
        for _ in 0..80 {
            let m = 0.5 * (a + b);
            if g(m) > 0.0 { b = m } else { a = m }
        }
        Some(0.5 * (a + b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const D: f64 = 0.45;

    #[test]
    fn lift_is_zero_up_d_horizontal_and_two_d_down() {
        let m = ProcessModel::rosi(Layout::Single);
        assert!(m.lift_of_angle(-FRAC_PI_2).abs() < 1e-12);
        assert!((m.lift_of_angle(0.0) - D).abs() < 1e-12);
        assert!((m.lift_of_angle(FRAC_PI_2) - 2.0 * D).abs() < 1e-12);
        for t in [-1.2, -0.4, 0.3, 1.1] {
            assert!((m.lift_of_angle(t) - D * (1.0 + f64::sin(t))).abs() < 1e-12);
        }
    }

    #[test]
    fn jacobians_match_central_differences() {
        for layout in [Layout::Single, Layout::Paired] {
            let m = ProcessModel::rosi(layout);
            let q = Joints::new(0.3, -0.5);
            let lin = m.evaluate(&q);
            let eps = 1e-6;
            for j in 0..layout.inputs() {
                let mut dq = Joints::zeros();
                dq[j] = eps;
                let fd =
                    (m.evaluate(&(q + dq)).outputs - m.evaluate(&(q - dq)).outputs) / (2.0 * eps);
                for o in 0..layout.outputs() {
                    assert!(
                        (fd[o] - lin.jacobian[(o, j)]).abs() < 1e-7,
                        "{layout:?} {o} {j}"
                    );
                }
            }
        }
    }

    #[test]
    fn paired_outputs_agree_with_the_four_tip_plane() {
        let m = ProcessModel::rosi(Layout::Paired);
        let (f, r) = (0.7, -0.2);
        let meas = m.measure(&FlipperAngles::new(f, r, f, r)).unwrap();
        let lin = m.evaluate(&Joints::new(f, r));
        assert!((meas.lift - lin.outputs[0]).abs() < 1e-12);
        assert!((meas.pitch - lin.outputs[1]).abs() < 1e-12);
        // Front tips lower than the rear ones lift the nose: negative pitch (nose up).
        assert!(lin.outputs[1] < 0.0);
    }

    #[test]
    fn joints_expand_and_bounds_follow_the_layout() {
        let m = ProcessModel::rosi(Layout::Paired);
        let angles = FlipperAngles::new(0.1, 0.2, 0.3, 0.4);
        assert!((m.joints(&angles) - Joints::new(0.2, 0.3)).norm() < 1e-15);
        assert_eq!(m.joint_extremes(&angles, true), Joints::new(0.3, 0.4));
        assert_eq!(
            m.expand(&Joints::new(1.0, 2.0)),
            FlipperAngles::new(1.0, 2.0, 1.0, 2.0)
        );
        let (lo, hi) = m.joint_bounds();
        let limits = m.kinematics().limits();
        assert_eq!((lo[0], hi[1]), (limits[0].lower, limits[1].upper));
        assert!(lo[0] < -1.0 && hi[1] > 1.0);
    }

    #[test]
    fn angle_of_lift_inverts_the_lift() {
        let m = ProcessModel::rosi(Layout::Single);
        let t = m.angle_of_lift(0.78).unwrap();
        assert!((m.lift_of_angle(t) - 0.78).abs() < 1e-9);
        assert!(m.angle_of_lift(0.95).is_none());
        assert!(m.angle_of_lift(0.0).is_none());
    }
}
