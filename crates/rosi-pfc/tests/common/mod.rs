//! Shared helpers of the integration tests: the kinematic plant and a deterministic noise source.
#![allow(dead_code)]

use rosi_kinematics::FlipperAngles;
use rosi_pfc::{Command, Measurement, ProcessModel};

/// Sample time of the thesis, s.
pub const DT: f64 = 0.05;

/// The kinematic plant `theta_dot = u` of the four flippers, measured through `model`.
pub struct Plant {
    /// The plant's kinematics (the "true" robot).
    pub model: ProcessModel,
    /// Flipper angles, rad.
    pub angles: FlipperAngles,
}

impl Plant {
    /// A plant at equal angles `theta` (rad).
    pub fn new(model: ProcessModel, theta: f64) -> Self {
        Self {
            model,
            angles: FlipperAngles::repeat(theta),
        }
    }

    /// The measurement of the current angles.
    pub fn measure(&self) -> Measurement {
        self.model.measure(&self.angles).unwrap()
    }

    /// Applies the command for one sample time.
    pub fn apply(&mut self, command: &Command) {
        self.angles += DT * command.speeds;
    }
}

/// A record of a closed-loop run.
#[derive(Debug, Default)]
pub struct Run {
    /// Measured lift per sample, m.
    pub lift: Vec<f64>,
    /// Measured pitch per sample, rad.
    pub pitch: Vec<f64>,
    /// Applied input per sample, rad/s.
    pub input: Vec<[f64; 2]>,
    /// Lowest and highest flipper angle seen, rad.
    pub angle_range: (f64, f64),
}

impl Run {
    /// Records one sample.
    pub fn record(&mut self, m: &Measurement, c: &Command) {
        if self.lift.is_empty() {
            self.angle_range = (f64::INFINITY, f64::NEG_INFINITY);
        }
        self.lift.push(m.lift);
        self.pitch.push(m.pitch);
        self.input.push([c.input[0], c.input[1]]);
        for &a in m.angles.iter() {
            self.angle_range.0 = self.angle_range.0.min(a);
            self.angle_range.1 = self.angle_range.1.max(a);
        }
    }

    /// Overshoot of the lift past `target` from `start`, percent of the step.
    pub fn overshoot_percent(&self, start: f64, target: f64) -> f64 {
        let step = target - start;
        let worst = self
            .lift
            .iter()
            .map(|y| (y - target) * step.signum())
            .fold(0.0, f64::max);
        100.0 * worst / step.abs()
    }

    /// Largest absolute input, rad/s.
    pub fn max_input(&self) -> f64 {
        self.input
            .iter()
            .flat_map(|u| u.iter())
            .fold(0.0, |m: f64, u| m.max(u.abs()))
    }

    /// Largest change of the input between samples, rad/s.
    pub fn max_input_step(&self) -> f64 {
        let mut worst: f64 = self
            .input
            .first()
            .map_or(0.0, |u| u[0].abs().max(u[1].abs()));
        for w in self.input.windows(2) {
            for (now, before) in w[1].iter().zip(&w[0]) {
                worst = worst.max((now - before).abs());
            }
        }
        worst
    }
}

/// A deterministic standard-normal generator (xorshift64* and Box-Muller).
pub struct Noise(u64);

impl Noise {
    /// A generator with `seed` (non-zero).
    pub fn new(seed: u64) -> Self {
        Self(seed.max(1))
    }

    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        ((v >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// One sample of N(0, 1).
    pub fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}
