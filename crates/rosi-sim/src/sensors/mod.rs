//! Simulated sensors: joint encoders, IMU, ground truth, the VLP-16 and the 2D laser.
//!
//! Each sensor has a rate, noise parameters and (where it has one) a mounting pose in
//! base_link, all from [`SensorConfig`]; the mounting poses default to the URDF's
//! ([`rosi_kinematics::SensorFrames`]). The readings are the bus messages of `rosi-bus`, filled
//! in place, so the sim node publishes them as they are. Noise is Gaussian from a ChaCha8
//! generator seeded by the run's seed, one stream per sensor, so runs are reproducible.

mod encoders;
mod imu;
mod laser;
mod lidar;
mod noise;
mod rays;

pub use encoders::EncoderConfig;
pub use imu::ImuConfig;
pub use laser::LaserConfig;
pub use lidar::LidarConfig;

pub(crate) use encoders::Encoders;
pub use imu::GRAVITY;
pub(crate) use imu::ImuSensor;
pub(crate) use laser::Laser;
pub(crate) use lidar::Lidar;

use crate::error::{SimError, check_min};
use rosi_kinematics::RobotGeometry;

/// Configuration of every simulated sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorConfig {
    /// Flipper and wheel encoders.
    pub encoders: EncoderConfig,
    /// The IMU.
    pub imu: ImuConfig,
    /// Rate of the ground-truth pose and twist, Hz.
    pub ground_truth_rate_hz: f64,
    /// The VLP-16, or `None` to leave it out.
    pub lidar: Option<LidarConfig>,
    /// The 2D laser, or `None` to leave it out.
    pub laser: Option<LaserConfig>,
}

impl SensorConfig {
    /// Every sensor with its default parameters, mounted as in `geometry`.
    pub fn for_geometry(geometry: &RobotGeometry) -> Self {
        Self {
            encoders: EncoderConfig::default(),
            imu: ImuConfig::mounted(geometry.sensors.imu),
            ground_truth_rate_hz: 100.0,
            lidar: Some(LidarConfig::mounted(geometry.sensors.lidar)),
            laser: Some(LaserConfig::mounted(geometry.sensors.laser)),
        }
    }

    /// Only the encoders, the IMU and ground truth (no ray-cast sensors).
    pub fn without_ray_sensors(mut self) -> Self {
        self.lidar = None;
        self.laser = None;
        self
    }

    /// Sets the VLP-16 configuration (`None` leaves it out).
    pub fn with_lidar(mut self, lidar: Option<LidarConfig>) -> Self {
        self.lidar = lidar;
        self
    }

    /// Sets the 2D laser configuration (`None` leaves it out).
    pub fn with_laser(mut self, laser: Option<LaserConfig>) -> Self {
        self.laser = laser;
        self
    }

    /// Checks every parameter.
    pub(crate) fn validate(&self) -> Result<(), SimError> {
        self.encoders.validate()?;
        self.imu.validate()?;
        check_rate("ground-truth rate (Hz)", self.ground_truth_rate_hz)?;
        if let Some(lidar) = &self.lidar {
            lidar.validate()?;
        }
        if let Some(laser) = &self.laser {
            laser.validate()?;
        }
        Ok(())
    }
}

impl Default for SensorConfig {
    /// [`SensorConfig::for_geometry`] of [`RobotGeometry::rosi`].
    fn default() -> Self {
        Self::for_geometry(&RobotGeometry::rosi())
    }
}

/// Checks a sensor rate, Hz.
pub(crate) fn check_rate(name: &'static str, hz: f64) -> Result<u64, SimError> {
    let hz = check_min(name, hz, 0.0, true)?;
    if hz > 10_000.0 {
        return Err(SimError::invalid(name, hz, "must be at most 10 kHz"));
    }
    Ok((1e9 / hz).round() as u64)
}

/// Checks a noise standard deviation (finite, >= 0).
pub(crate) fn check_noise(name: &'static str, sigma: f64) -> Result<f64, SimError> {
    check_min(name, sigma, 0.0, false)
}

/// When a periodic sensor is due.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Schedule {
    period_ns: u64,
    next_ns: u64,
}

impl Schedule {
    /// A schedule of `period_ns`, first due at time 0.
    pub(crate) fn new(period_ns: u64) -> Self {
        Self {
            period_ns,
            next_ns: 0,
        }
    }

    /// Whether a sample is due at `now_ns`; if so, the next one is scheduled.
    pub(crate) fn due(&mut self, now_ns: u64) -> bool {
        if now_ns < self.next_ns {
            return false;
        }
        while self.next_ns <= now_ns {
            self.next_ns += self.period_ns;
        }
        true
    }
}
