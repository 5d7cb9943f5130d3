//! The IMU: orientation, angular rate and specific force, with noise and constant biases.

use super::noise::Noise;
use super::{Schedule, check_noise, check_rate};
use crate::error::SimError;
use crate::state::RobotState;
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use rosi_bus::{Header, Imu};
use rosi_kinematics::Pose;

/// Standard gravity, m/s^2.
pub const GRAVITY: f64 = 9.81;

/// Configuration of the IMU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuConfig {
    /// Mounting pose of the IMU frame in base_link.
    pub mount: Pose,
    /// Rate of [`Imu`], Hz.
    pub rate_hz: f64,
    /// Standard deviation of the orientation noise (each axis of a small rotation), rad.
    pub orientation_noise: f64,
    /// Standard deviation of the angular rate white noise, rad/s.
    pub gyro_noise: f64,
    /// Standard deviation of the constant angular rate bias drawn once per run, rad/s.
    pub gyro_bias: f64,
    /// Standard deviation of the acceleration white noise, m/s^2.
    pub accel_noise: f64,
    /// Standard deviation of the constant acceleration bias drawn once per run, m/s^2.
    pub accel_bias: f64,
}

impl ImuConfig {
    /// The defaults (a MEMS IMU of the Motus class at 100 Hz) at `mount`.
    pub fn mounted(mount: Pose) -> Self {
        Self {
            mount,
            rate_hz: 100.0,
            orientation_noise: 0.002,
            gyro_noise: 0.002,
            gyro_bias: 0.001,
            accel_noise: 0.02,
            accel_bias: 0.02,
        }
    }

    /// Checks the parameters.
    pub(crate) fn validate(&self) -> Result<(), SimError> {
        check_rate("IMU rate (Hz)", self.rate_hz)?;
        check_noise("IMU orientation noise (rad)", self.orientation_noise)?;
        check_noise("IMU gyro noise (rad/s)", self.gyro_noise)?;
        check_noise("IMU gyro bias (rad/s)", self.gyro_bias)?;
        check_noise("IMU acceleration noise (m/s^2)", self.accel_noise)?;
        check_noise("IMU acceleration bias (m/s^2)", self.accel_bias)?;
        Ok(())
    }
}

/// The IMU and its last reading.
#[derive(Debug, Clone)]
pub(crate) struct ImuSensor {
    config: ImuConfig,
    schedule: Schedule,
    noise: Noise,
    gyro_bias: Vector3<f64>,
    accel_bias: Vector3<f64>,
    /// World velocity of the IMU point at the previous step, m/s.
    last_velocity: Option<Vector3<f64>>,
    /// World acceleration of the IMU point over the last step, m/s^2.
    acceleration: Vector3<f64>,
    /// The last reading.
    pub reading: Imu,
}

impl ImuSensor {
    /// The IMU of `config` with noise stream `stream` of `seed`.
    pub(crate) fn new(config: ImuConfig, seed: u64, stream: u64) -> Result<Self, SimError> {
        config.validate()?;
        let mut noise = Noise::new(seed, stream);
        Ok(Self {
            schedule: Schedule::new(check_rate("IMU rate (Hz)", config.rate_hz)?),
            gyro_bias: noise.gaussian3(config.gyro_bias),
            accel_bias: noise.gaussian3(config.accel_bias),
            config,
            noise,
            last_velocity: None,
            acceleration: Vector3::zeros(),
            reading: Imu::default(),
        })
    }

    /// Tracks the IMU point's acceleration (every step) and takes a reading if one is due;
    /// returns whether it did. The specific force is `R^T (a - g)` in the IMU frame, with the
    /// acceleration `a` of the IMU point by finite differences over the last step; the angular
    /// rate is the chassis' in the IMU frame; the orientation is the IMU frame's in the world.
    pub(crate) fn update(&mut self, state: &RobotState, dt: f64) -> bool {
        let imu_world = state.base.compose(&self.config.mount);
        let lever = imu_world.translation - state.base.translation;
        let velocity = state.linvel + state.angvel.cross(&lever);
        if let Some(last) = self.last_velocity {
            self.acceleration = (velocity - last) / dt;
        }
        self.last_velocity = Some(velocity);
        if !self.schedule.due(state.time_ns) {
            return false;
        }
        let c = self.config;
        let r_t = imu_world.rotation.inverse();
        let gravity = Vector3::new(0.0, 0.0, -GRAVITY);
        let force = r_t * (self.acceleration - gravity) + self.accel_bias;
        let rate = r_t * state.angvel + self.gyro_bias;
        let tilt = Rotation3::new(self.noise.gaussian3(c.orientation_noise));
        let q = UnitQuaternion::from_rotation_matrix(&(imu_world.rotation * tilt));
        let force = force + self.noise.gaussian3(c.accel_noise);
        let rate = rate + self.noise.gaussian3(c.gyro_noise);
        let msg = &mut self.reading;
        msg.header = Header {
            stamp_ns: state.time_ns,
            seq: msg.header.seq + 1,
        };
        msg.orientation = [q.i, q.j, q.k, q.w];
        msg.angular_velocity = rate.into();
        msg.linear_acceleration = force.into();
        true
    }
}
