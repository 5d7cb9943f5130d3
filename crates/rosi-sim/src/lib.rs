//! Deterministic, headless rapier3d simulation of ROSI: the robot from the URDF model of
//! `rosi-kinematics`, the `flat`, `step`, `rail`, `drop` and `inspection` scenarios, tracks as
//! conveyor belts, and simulated encoders, IMU, ground truth, VLP-16 and 2D laser filling the
//! bus messages of `rosi-bus`.
//!
//! # Frames, units, time
//!
//! World frame z up (REP 103), the ground's top at z = 0; base_link as in `rosi-kinematics`.
//! SI units, radians; flipper angles in the project convention (0 straight out, positive lowers
//! the tip); module order 1 front-right, 2 rear-right, 3 front-left, 4 rear-left. [`Sim`] owns
//! simulated time, a `u64` of nanoseconds advanced by a fixed physics step (default 200 Hz).
//!
//! # Robot
//!
//! Built from [`rosi_kinematics::RobotGeometry`]: the chassis box with its mass and inertia (the
//! wheels' added: they are rigid on it, the drive being the belts below), four flipper arms on
//! revolute multibody joints (reduced coordinates, rooted at the chassis: with impulse joints
//! a 2 kg arm between the 52 kg chassis and the ground did not converge enough to lift the
//! robot) driven as velocity motors with the model's effort, speed and angle limits. Each
//! flipper's collider is the convex hull of its track loop: a pulley of the wheel radius at
//! the pivot and one of half the arm thickness ending at the flipper length. The robot cannot
//! sleep, so a commanded robot never freezes. Friction is rapier's Coulomb model (one friction
//! constraint per contact point), which reproduces the skid-steer turning rate.
//!
//! # Tracks
//!
//! The belt of module i runs about its lateral axis `y` at `v_i = omega_i r_eff` (wheel speed
//! times the model's effective wheel radius). At a contact with outward normal `n` it moves at
//! `v_i (y x n)` relative to the body: backward on the ground run, down on a flipper's front,
//! forward on its top. Rapier's contact-modification hook (`ActiveHooks::MODIFY_SOLVER_CONTACTS`
//! on every wheel and flipper collider) sets that as the contact's tangent velocity, and the
//! solver cancels the belt's motion against the ground within the friction cone, as for a
//! conveyor belt. So the robot climbs on its flipper tracks.
//!
//! Limits of the model: the drive is an ideal velocity source (the wheels' torque limit is not
//! enforced; traction is limited by friction only); belts are massless, rigid and convex (no
//! wrapping over an edge, no grousers, no sag); contacts on a track's side walls and on the
//! chassis get no belt velocity; the belt's reaction torque acts on the flipper joint (a real
//! belt returns it to the drive sprocket); friction is isotropic, so skid-steer slip follows
//! from contact friction, not from a fitted ICR model. The flipper motors are compliant under
//! load: with the physics' 2 solver iterations a multibody joint motor does not converge, and
//! a loaded flipper commanded to stop turns on. On flat ground, the robot standing on its four
//! tips at 0.30 rad, the front pair creeps up at 0.029 rad/s and the rear pair 0.001 rad/s
//! (0.015 and 0.0075 rad/s at 4 and 8 iterations; ten times the damping changes nothing). A
//! real geared servo holding its commanded angle would not creep, so the default drive,
//! [`FlipperDrive::Servo`], adds such a servo's position loop; `rosi-cli sim --flipper-drive
//! motor` (the default until 2026-12-24) runs the motor alone.
//!
//! # Sensors
//!
//! See [`sensors`]: each with rate, noise and mounting from [`SensorConfig`], filled into the
//! `rosi-bus` messages. The VLP-16 fires its azimuth columns progressively across the physics
//! steps of a sweep, from the sensor pose interpolated at each firing time, and stamps each
//! point with its time after the sweep's start. Ray casts go through rapier's query pipeline
//! and ignore the robot's own colliders.
//!
//! # Determinism
//!
//! rapier's `enhanced-determinism` feature, one thread, integer nanosecond time and one seeded
//! ChaCha8 stream per sensor: the same configuration, seed and commands give a bitwise
//! identical run; the seed changes the noise only.

mod config;
mod convert;
mod error;
mod robot;
mod scenario;
pub mod sensors;
mod state;
mod tracks;
mod world;

pub use config::{DEFAULT_PHYSICS_RATE_HZ, FlipperDrive, SERVO_GAIN, SERVO_LEAD, SimConfig};
pub use error::SimError;
pub use scenario::{
    DEFAULT_FRICTION, HALL_LENGTH, HALL_WALL_HEIGHT, HALL_WALL_THICKNESS, HALL_WIDTH, HALL_X_MIN,
    MAX_FRICTION, OBSTACLE_WIDTH, PLATFORM_LENGTH, PLATFORM_WIDTH, RAIL_BASE_FRACTION,
    RAIL_BASE_WIDTH, RAIL_HEAD_FRACTION, RAIL_HEAD_WIDTH, RAIL_WEB_WIDTH, STEP_LENGTH, Scenario,
    ScenarioKind,
};
pub use sensors::{EncoderConfig, ImuConfig, LaserConfig, LidarConfig, SensorConfig};
pub use world::{Readings, Sim};
