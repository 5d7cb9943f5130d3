//! The 2D laser (a Hokuyo, thesis 4.1) that profiles the terrain ahead.

use super::noise::Noise;
use super::rays::RayCaster;
use super::{Schedule, check_noise, check_rate};
use crate::convert::{rot_to_rapier, vec_to_rapier};
use crate::error::SimError;
use rapier3d::prelude::{PhysicsWorld, Vector};
use rosi_bus::{Header, LASER_SCAN_CAPACITY, LaserScan};
use rosi_kinematics::Pose;

/// Configuration of the 2D laser.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaserConfig {
    /// Mounting pose of the laser frame in base_link (the scan plane is its x-y plane).
    pub mount: Pose,
    /// Scan rate, Hz.
    pub rate_hz: f64,
    /// Field of view, rad, centred on the laser's x axis.
    pub field_of_view: f64,
    /// Angle between beams, rad.
    pub resolution: f64,
    /// Shortest range, m (nearer returns read as no return).
    pub range_min: f64,
    /// Largest range, m.
    pub range_max: f64,
    /// Standard deviation of the range noise, m.
    pub range_noise: f64,
}

impl LaserConfig {
    /// The thesis' laser at `mount`: 10 Hz, 240 degrees, 0.36 degree, 0.02 to 5.6 m, 1 cm noise.
    pub fn mounted(mount: Pose) -> Self {
        Self {
            mount,
            rate_hz: 10.0,
            field_of_view: 240f64.to_radians(),
            resolution: 0.36f64.to_radians(),
            range_min: 0.02,
            range_max: 5.6,
            range_noise: 0.01,
        }
    }

    /// Number of beams: both ends of the field of view included.
    pub fn beams(&self) -> usize {
        (self.field_of_view / self.resolution + 1e-9).floor() as usize + 1
    }

    /// Checks the parameters.
    pub(crate) fn validate(&self) -> Result<(), SimError> {
        check_rate("laser rate (Hz)", self.rate_hz)?;
        check_noise("laser range noise (m)", self.range_noise)?;
        if !(self.field_of_view > 0.0 && self.field_of_view <= std::f64::consts::TAU) {
            return Err(SimError::invalid(
                "laser field of view (rad)",
                self.field_of_view,
                "must lie in (0, 2 pi]",
            ));
        }
        if !(self.resolution.is_finite() && self.resolution > 0.0)
            || self.beams() > LASER_SCAN_CAPACITY
        {
            return Err(SimError::invalid(
                "laser resolution (rad)",
                self.resolution,
                format!("must be > 0 and give at most {LASER_SCAN_CAPACITY} beams"),
            ));
        }
        if !(self.range_min >= 0.0 && self.range_max > self.range_min && self.range_max.is_finite())
        {
            return Err(SimError::invalid(
                "laser max range (m)",
                self.range_max,
                "must be finite and above the min range (>= 0)",
            ));
        }
        Ok(())
    }
}

/// The 2D laser and its last scan.
#[derive(Debug, Clone)]
pub(crate) struct Laser {
    config: LaserConfig,
    schedule: Schedule,
    noise: Noise,
    directions: Vec<Vector>,
    ranges: Vec<f32>,
    /// The last scan.
    pub scan: Box<LaserScan>,
}

impl Laser {
    /// The laser of `config` with noise stream `stream` of `seed`.
    pub(crate) fn new(config: LaserConfig, seed: u64, stream: u64) -> Result<Self, SimError> {
        config.validate()?;
        let angle_min = -config.field_of_view / 2.0;
        let directions = (0..config.beams())
            .map(|i| {
                let a = angle_min + config.resolution * i as f64;
                Vector::new(a.cos() as f32, a.sin() as f32, 0.0)
            })
            .collect::<Vec<_>>();
        let mut scan = Box::new(LaserScan::default());
        scan.angle_min = angle_min;
        scan.angle_increment = config.resolution;
        scan.range_min = config.range_min as f32;
        scan.range_max = config.range_max as f32;
        Ok(Self {
            schedule: Schedule::new(check_rate("laser rate (Hz)", config.rate_hz)?),
            ranges: Vec::with_capacity(directions.len()),
            directions,
            config,
            noise: Noise::new(seed, stream),
            scan,
        })
    }

    /// Takes a scan if one is due (all beams at once from the current pose, base at `base`);
    /// returns whether it did. A beam without a return within range reads `+inf` (REP 117).
    pub(crate) fn update(&mut self, world: &PhysicsWorld, now_ns: u64, base: &Pose) -> bool {
        if !self.schedule.due(now_ns) {
            return false;
        }
        let sensor = base.compose(&self.config.mount);
        let origin = vec_to_rapier(&sensor.translation);
        let rotation = rot_to_rapier(&sensor.rotation);
        let caster = RayCaster::new(world);
        let (min, max) = (self.config.range_min as f32, self.config.range_max as f32);
        self.ranges.clear();
        for dir in &self.directions {
            let range = caster
                .range(origin, rotation * *dir, max)
                .map(|r| r + self.noise.gaussian(self.config.range_noise) as f32)
                .filter(|r| (min..=max).contains(r))
                .unwrap_or(f32::INFINITY);
            self.ranges.push(range);
        }
        self.scan.header = Header {
            stamp_ns: now_ns,
            seq: self.scan.header.seq + 1,
        };
        // Validation keeps the beams within the scan's capacity.
        let _ = self.scan.set_ranges(&self.ranges);
        true
    }
}
