//! Robot model and kinematics of ROSI (thesis ch. 3), restated once in REP-103 frames.
//!
//! # Frames and units
//!
//! REP 103 throughout: `base_link` has x forward, y left, z up; right-handed; SI units; angles
//! in radians. Roll, pitch and yaw are the ZYX angles, `R = Rz(yaw) Ry(pitch) Rx(roll)`, so a
//! positive pitch is nose down and a positive roll is left side up. The thesis draws its
//! flipper geometry with z pointing down; every formula here is rewritten for z up.
//!
//! # Modules
//!
//! Four traction modules, numbered as in the ROSI challenge: 1 front-right, 2 rear-right,
//! 3 front-left, 4 rear-left ([`ModuleId`]). Every per-module array (angles, contact points,
//! Jacobian columns) uses this order. (The thesis' section 3.4 calls f1, f4 the front flippers;
//! its coordinates put f1, f2 at the front. Neither numbering is used here.)
//!
//! # The flipper angle convention
//!
//! `theta_i` is the angle of flipper arm i, pivot to tip, below the outward horizontal of the
//! body, in the body's x-z plane: `0` points the arm straight out (forward at the front,
//! backward at the rear), `pi/2` straight down, `pi` inward under the body; negative angles
//! raise the tip above the pivot. A positive flipper speed therefore pushes the tip toward the
//! ground on every module, as in the thesis ("a positive response means that the flipper is
//! rotating to the floor direction"). Real ROSI versions disagree on signs and zeros; the
//! driver maps raw joints into this convention, never the algorithms.
//!
//! The tip of module i is at `p_i = pivot_i + d (+-cos theta_i, 0, -sin theta_i)` (+ at the
//! front, - at the rear), d the flipper length.
//!
//! # Height and orientation mobility
//!
//! The contact plane of the four tips ([`ContactPlane::from_contacts`]) has the unit normal `n`
//! (pointing toward the body) and the height `h`, the distance from the base_link origin to the
//! plane (eq. 3.19). For equal angles on all four flippers the plane is level and
//! `h = d sin(theta) - z_pivot`: the thesis' `d sin(theta)`, measured from the pivots' level
//! (`z_pivot = -0.0993 m` below base_link on ROSI). [`FlipperKinematics::evaluate`] returns `h`,
//! `dh/dtheta`, `dn/dtheta` and the orientation Jacobian `J_omega` with
//! `omega = J_omega theta_dot`, the angular velocity of the body relative to the plane, in
//! base_link (eq. 3.26 corrected: the inverse of a skew matrix does not exist; the minimal-norm
//! rate that turns `n` into `n + dn` is used). The rotation of the body about the plane normal
//! is not determined by the contacts and is not part of `J_omega`.
//!
//! # Drive
//!
//! [`Pose2::integrate`] is the unicycle of eq. 3.32; [`DifferentialDrive`] is eq. 3.33 and
//! [`SkidSteer`] is ROSI's ICR model. [`PostureController`] is the polar regulator of
//! eq. 3.35-3.39 (with eq. 3.36 corrected) and [`WaypointFollower`] follows a route.
//!
//! # Example
//!
//! ```
//! use rosi_kinematics::{FlipperAngles, FlipperKinematics, RobotGeometry};
//!
//! let geometry = RobotGeometry::rosi();
//! let kin = FlipperKinematics::new(&geometry);
//! let theta = FlipperAngles::repeat(0.5);
//! let m = kin.evaluate(&theta).unwrap();
//! let expected = geometry.flipper_length * 0.5f64.sin() - geometry.modules[0].pivot.z;
//! assert!((m.height() - expected).abs() < 1e-12);
//! ```

mod contact;
mod drive;
mod error;
mod geometry;
mod mobility;
mod plane;
mod pose;
mod posture;
mod rotation;
mod urdf;
mod waypoint;

pub use contact::{ContactPoints, FlipperAngles, FlipperKinematics};
pub use drive::{DifferentialDrive, Pose2, SideSpeeds, SkidSteer};
pub use error::{ControlError, DegenerateContacts, ModelError};
pub use geometry::{
    Chassis, JointLimits, LinkInertia, ModuleId, RobotGeometry, SensorFrames, SkidSteerParams,
    TractionModule,
};
pub use mobility::Mobility;
pub use plane::ContactPlane;
pub use pose::{
    Pose, Twist, rotation_angle, rotation_from_rpy, rotation_vector, rpy_from_rotation, skew,
    transform_twist, vee,
};
pub use posture::{PolarError, PostureController, PostureGains, wrap_angle};
pub use rotation::rotation_between;
pub use waypoint::{FollowerCommand, FollowerConfig, Waypoint, WaypointFollower};
