//! Predictive Functional Control of the ROSI body lift through the flippers (thesis 4.4-4.5,
//! 5.3), a constrained predictive controller on clarabel, and the obstacle negotiation sequence.
//!
//! The core has no I/O, threads or bus: a node feeds it plain values every sample time.
//! Frames, units and the flipper-angle convention are those of rosi-kinematics (REP 103, SI,
//! `theta` below the outward horizontal, positive speed pushes the tip toward the ground).
//!
//! # The controlled output
//!
//! The thesis' height function f_h (eq. 3.19; [`rosi_kinematics::FlipperKinematics`]) is the
//! distance from the base_link origin to the plane of the four flipper tips; for equal angles
//! it is `d sin(theta) - z_pivot` and never exceeds `d + |z_pivot|`, yet Tables 5.2 and 5.4 ask
//! for 0.78 m and 0.86 m (DESIGN.md correction 8). Eq. 5.2 resolves it: the thesis controls
//! `y = d - f_h` with the flippers "upward as an initial condition y_p = 0.0", i.e. the
//! displacement of the tip plane from its position with every flipper straight up. This crate
//! controls exactly that, called the **lift**:
//!
//! `lift(theta) = f_h(theta) - f_h(theta_1..4 = -pi/2)`, m,
//!
//! with f_h from rosi-kinematics (four-tip plane when measuring, paired closed form inside the
//! model). For equal angles `lift = d (1 + sin theta)`: 0 with the flippers up, d = 0.45 m
//! horizontal, 2d = 0.90 m straight down. It rises monotonically over `[-pi/2, pi/2]`; on the
//! URDF's workspace (-70 deg .. 70 deg) every lift in [0.027, 0.873] m has exactly one angle
//! ([`ProcessModel::angle_of_lift`]).
//!
//! The thesis' references then mean, with the wheels (radius 0.13 m) on the ground and the
//! chassis bottom 0.081 m below the pivots:
//!
//! | task | state | lift | theta | meaning |
//! |---|---|---|---|---|
//! | step 0.14 m | A, D | 0.25 m | -26.4 deg | tips 0.33 m above the ground, over the edge |
//! | step | B, C | 0.78 m | 47.2 deg | tips press down: pivots 0.33 m up, chassis bottom 0.25 m up |
//! | rail 0.18 m | A, D | 0.30 m | -19.5 deg | tips 0.28 m above the ground, over the rail head |
//! | rail | B, C | 0.86 m | 65.7 deg | pivots 0.41 m up, chassis bottom 0.33 m up |
//!
//! so the tables are shipped unchanged in this definition ([`SequenceConfig::thesis_step`],
//! [`SequenceConfig::thesis_rail`], `presets/*.toml`; beyond them the presets add the creep,
//! the rail's earliest descent, both presets' latest descent and levelling in B, and the
//! rail's rear climb of [`sequence`]). In the paired layout the second output is the body pitch relative to the
//! tip plane, REP 103 (positive nose down), as [`rosi_kinematics::Mobility::pitch`].
//!
//! # Use from a node, every 0.05 s
//!
//! ```
//! use rosi_pfc::{Layout, Pfc, PfcConfig, ProcessModel, Sequence, SequenceConfig,
//!     SequenceInput, FlipperAction, Setpoint};
//! use rosi_kinematics::{FlipperAngles, RobotGeometry};
//!
//! let model = ProcessModel::rosi(Layout::Single);
//! let mut pfc = Pfc::new(PfcConfig::default(), model.clone()).unwrap();
//! let mut sequence = Sequence::new(SequenceConfig::thesis_step(), &RobotGeometry::rosi()).unwrap();
//!
//! let (now_ns, pitch_from_imu) = (50_000_000u64, 0.0);
//! let angles = FlipperAngles::repeat(-1.2); // from the joint encoders
//! let decision = sequence.update(now_ns, &SequenceInput {
//!     stamp_ns: now_ns, pitch: pitch_from_imu, angles, valid: true, lift: f64::NAN,
//!     travelled: 0.0 });
//! let speeds = match decision.flippers {
//!     FlipperAction::Track(p) => {
//!         let measurement = model.measure(&angles).unwrap();
//!         pfc.step(&measurement, &Setpoint::lift(p.lift, p.alpha)).unwrap().speeds
//!     }
//!     FlipperAction::Hold => FlipperAngles::zeros(),
//! };
//! assert!(speeds.iter().all(|u| u.abs() <= 0.24));
//! assert!(decision.traction_allowed);
//! ```
//!
//! [`QpController::step`] takes the same inputs as [`Pfc::step`] and returns the same
//! [`Command`] plus the solver outcome ([`QpOutcome`]: on any status but solved the PFC move is
//! applied and the status reported).
//!
//! On [`FlipperAction::Hold`] (Fault) command zero speed and do not step the controller: its
//! independent model then stays with the held flippers. After [`Sequence::reset`], call
//! [`Pfc::reset`] (or [`QpController::reset`]) so the model restarts from the measured angles.
//! A [`StepError`] leaves the controller unchanged; hold the flippers for that sample.
//!
//! # Choosing the table from the obstacle ahead
//!
//! With a [`ChoiceConfig`] ([`Config::choice`], `[choice]` in a file), a [`TableChoice`] picks
//! the step, the high-step, the rail or the drop table from the laser profile of the obstacle
//! ahead while the robot approaches in A, and puts it in force through [`Sequence::retune`]
//! ([`choice`]); a drop also starts the sequence before its edge ([`Sequence::expect_drop`]).
//!
//! # Limits
//!
//! Every move passes the rate limit, the saturator (0.24 rad/s by default, thesis 5.3) and the
//! joint-workspace guard, and the limited move is what the independent model integrates (no
//! windup). The guard admits only speeds from which the flipper can still stop, under the rate
//! limit, before its joint limit, so no flipper leaves the workspace within the horizon or after
//! it ([`limits`]). The QP states the same limits as constraints over its horizon.

pub mod basis;
pub mod choice;
pub mod compensation;
pub mod config;
mod error;
pub mod limits;
pub mod model;
pub mod pfc;
pub mod qp;
pub mod reference;
pub mod sequence;

pub use choice::{ObstacleClass, Sighting, TableChange, TableChoice};
pub use config::{
    ChoiceConfig, Config, Creep, DriveConfig, Levelling, PfcConfig, QpConfig, RearClimb,
    SequenceConfig, StateParams, StateTable,
};
pub use error::{ConfigError, StepError};
pub use limits::{LimitFlags, Limiter};
pub use model::{Joints, Layout, Linearization, Measurement, ProcessModel};
pub use pfc::{Command, Pfc, Setpoint};
pub use qp::{QpCommand, QpController, QpOutcome, SolverStatus};
pub use reference::{alpha_from_response_time, reference_trajectory};
pub use sequence::{
    Cause, Decision, FaultCause, FlipperAction, LEVELLING_LIMIT_MARGIN_DEG, REAR_CLIMB_GAIN,
    REAR_REJOIN_TOLERANCE_DEG, Sequence, SequenceInput, State, Transition,
};
