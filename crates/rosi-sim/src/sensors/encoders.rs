//! Joint encoders: flipper angles and speeds, wheel angles and speeds.

use super::noise::Noise;
use super::{Schedule, check_noise, check_rate};
use crate::error::SimError;
use crate::state::RobotState;
use rosi_bus::{Header, JointState};

/// Configuration of the joint encoders.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncoderConfig {
    /// Rate of [`JointState`], Hz.
    pub rate_hz: f64,
    /// Standard deviation of the flipper and wheel angle noise, rad.
    pub angle_noise: f64,
    /// Standard deviation of the flipper and wheel speed noise, rad/s.
    pub speed_noise: f64,
}

impl Default for EncoderConfig {
    /// 100 Hz, 0.002 rad and 0.01 rad/s of noise.
    fn default() -> Self {
        Self {
            rate_hz: 100.0,
            angle_noise: 0.002,
            speed_noise: 0.01,
        }
    }
}

impl EncoderConfig {
    /// Checks the parameters.
    pub(crate) fn validate(&self) -> Result<(), SimError> {
        check_rate("encoder rate (Hz)", self.rate_hz)?;
        check_noise("encoder angle noise (rad)", self.angle_noise)?;
        check_noise("encoder speed noise (rad/s)", self.speed_noise)?;
        Ok(())
    }
}

/// The encoders and their last [`JointState`].
#[derive(Debug, Clone)]
pub(crate) struct Encoders {
    config: EncoderConfig,
    schedule: Schedule,
    noise: Noise,
    /// The last reading.
    pub reading: JointState,
}

impl Encoders {
    /// Encoders of `config` with noise stream `stream` of `seed`.
    pub(crate) fn new(config: EncoderConfig, seed: u64, stream: u64) -> Result<Self, SimError> {
        config.validate()?;
        Ok(Self {
            schedule: Schedule::new(check_rate("encoder rate (Hz)", config.rate_hz)?),
            config,
            noise: Noise::new(seed, stream),
            reading: JointState::default(),
        })
    }

    /// Takes a reading if one is due; returns whether it did.
    ///
    /// Flippers: measured angle, speed relative to the chassis; their torque is not
    /// reported (0). Wheels: the drive is an ideal velocity source (see [`crate::tracks`]), so the wheel
    /// speed is the commanded one and the angle its integral; the wheel effort is not modelled
    /// (0).
    pub(crate) fn update(&mut self, state: &RobotState) -> bool {
        if !self.schedule.due(state.time_ns) {
            return false;
        }
        let (a, s) = (self.config.angle_noise, self.config.speed_noise);
        let r = &mut self.reading;
        r.header = Header {
            stamp_ns: state.time_ns,
            seq: r.header.seq + 1,
        };
        for i in 0..4 {
            r.flippers.position[i] = state.flipper_angles[i] + self.noise.gaussian(a);
            r.flippers.velocity[i] = state.flipper_speeds[i] + self.noise.gaussian(s);
            r.flippers.effort[i] = 0.0;
            r.wheels.position[i] = state.wheel_angles[i] + self.noise.gaussian(a);
            r.wheels.velocity[i] = state.wheel_speeds[i] + self.noise.gaussian(s);
            r.wheels.effort[i] = 0.0;
        }
        true
    }
}
