//! Configuration of a simulation run: scenario, physics rate, seed, start and sensors.

use crate::error::{SimError, check_min};
use crate::scenario::Scenario;
use crate::sensors::SensorConfig;
use rosi_kinematics::Pose2;

/// Default physics rate, Hz (a 40 Hz control loop gets 5 physics steps per tick).
pub const DEFAULT_PHYSICS_RATE_HZ: f64 = 200.0;

/// How the simulated flipper drives follow their speed commands.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum FlipperDrive {
    /// The joint's velocity motor alone: a loaded flipper creeps, up to 0.03 rad/s commanded
    /// to stop (the crate docs' limits of the model).
    Motor,
    /// A geared servo's position loop on top: each flipper is held at its commanded speeds
    /// integrated (gain [`SERVO_GAIN`], the held angle at most [`SERVO_LEAD`] from the
    /// flipper's, so that a stalled arm does not wind it up), and does not creep. The default
    /// (since 2026-12-24; the motor's before), with which the project's closed-loop figures
    /// are taken: a real geared flipper drive holds its angle under load.
    #[default]
    Servo,
}

impl FlipperDrive {
    /// The drive's name (`motor`, `servo`).
    pub fn name(self) -> &'static str {
        match self {
            FlipperDrive::Motor => "motor",
            FlipperDrive::Servo => "servo",
        }
    }
}

/// Gain of the [`FlipperDrive::Servo`] position loop, 1/s: a creep of 0.03 rad/s is held
/// 0.0015 rad behind the command.
pub const SERVO_GAIN: f64 = 20.0;

/// The farthest the [`FlipperDrive::Servo`] loop's held angle leads (or lags) a flipper's, rad:
/// an arm stalled at its torque limit catches up by at most this much when it is freed.
pub const SERVO_LEAD: f64 = 0.05;

/// Everything a [`crate::Sim`] is built from. Built with [`SimConfig::new`] and the `with_*`
/// methods; validated by [`crate::Sim::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// The world the robot drives in.
    pub scenario: Scenario,
    /// Physics rate, Hz: each [`crate::Sim::step`] advances `1 / physics_rate_hz` seconds
    /// (rounded to whole nanoseconds).
    pub physics_rate_hz: f64,
    /// Seed of every noise source; the same seed, configuration and commands give a
    /// bitwise-identical run.
    pub seed: u64,
    /// Planar start pose of base_link in the world frame (x, y in m, yaw in rad). The robot is
    /// placed level, its lowest point just above the ground.
    pub start: Pose2,
    /// Initial flipper angles, rad, in module order (project convention); each must lie within
    /// the joint limits of the model.
    pub initial_flipper_angles: [f64; 4],
    /// The simulated sensors.
    pub sensors: SensorConfig,
    /// How the flipper drives follow their speed commands.
    pub flipper_drive: FlipperDrive,
}

impl SimConfig {
    /// A configuration for `scenario` with the defaults: 200 Hz physics, seed 0, start at the
    /// origin facing +x, flippers raised 20 degrees (wheeled mode), the default sensors.
    pub fn new(scenario: Scenario) -> Self {
        Self {
            scenario,
            physics_rate_hz: DEFAULT_PHYSICS_RATE_HZ,
            seed: 0,
            start: Pose2::default(),
            initial_flipper_angles: [-20f64.to_radians(); 4],
            sensors: SensorConfig::default(),
            flipper_drive: FlipperDrive::default(),
        }
    }

    /// Sets the physics rate, Hz.
    pub fn with_physics_rate(mut self, hz: f64) -> Self {
        self.physics_rate_hz = hz;
        self
    }

    /// Sets the noise seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Sets the planar start pose of base_link.
    pub fn with_start(mut self, start: Pose2) -> Self {
        self.start = start;
        self
    }

    /// Sets the initial flipper angles, rad.
    pub fn with_flipper_angles(mut self, angles: [f64; 4]) -> Self {
        self.initial_flipper_angles = angles;
        self
    }

    /// Sets the sensor configuration.
    pub fn with_sensors(mut self, sensors: SensorConfig) -> Self {
        self.sensors = sensors;
        self
    }

    /// Sets how the flipper drives follow their speed commands.
    pub fn with_flipper_drive(mut self, drive: FlipperDrive) -> Self {
        self.flipper_drive = drive;
        self
    }

    /// The physics step, ns.
    pub(crate) fn step_ns(&self) -> Result<u64, SimError> {
        let hz = check_min("physics rate (Hz)", self.physics_rate_hz, 0.0, true)?;
        if !(10.0..=10_000.0).contains(&hz) {
            return Err(SimError::invalid(
                "physics rate (Hz)",
                hz,
                "must lie in [10, 10000]",
            ));
        }
        Ok((1e9 / hz).round() as u64)
    }
}
