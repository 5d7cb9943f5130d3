//! The Velodyne VLP-16: 16 rings over +-15 degrees, swept in azimuth across the physics steps.

use super::noise::Noise;
use super::rays::RayCaster;
use super::{check_noise, check_rate};
use crate::convert::{rot_to_rapier, vec_to_rapier};
use crate::error::SimError;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rapier3d::prelude::{PhysicsWorld, Vector};
use rosi_bus::{CloudPoint, Header, POINT_CLOUD_CAPACITY, PointCloud};
use rosi_kinematics::Pose;

/// Configuration of the VLP-16.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidarConfig {
    /// Mounting pose of the sensor frame in base_link.
    pub mount: Pose,
    /// Rotation (sweep) rate, Hz.
    pub rate_hz: f64,
    /// Number of rings (lasers), spread evenly in elevation.
    pub rings: u16,
    /// Elevation of the lowest ring, rad.
    pub min_elevation: f64,
    /// Elevation of the highest ring, rad.
    pub max_elevation: f64,
    /// Azimuth step between firings, rad.
    pub azimuth_resolution: f64,
    /// Returns nearer than this are dropped, m.
    pub range_min: f64,
    /// Largest range, m.
    pub range_max: f64,
    /// Standard deviation of the range noise, m.
    pub range_noise: f64,
}

impl LidarConfig {
    /// The VLP-16 datasheet figures at `mount`: 10 Hz, 16 rings over +-15 degrees, 0.2 degree
    /// azimuth, 0.3 to 100 m, 1.5 cm range noise (its +-3 cm accuracy as two sigma).
    pub fn mounted(mount: Pose) -> Self {
        Self {
            mount,
            rate_hz: 10.0,
            rings: 16,
            min_elevation: (-15f64).to_radians(),
            max_elevation: 15f64.to_radians(),
            azimuth_resolution: 0.2f64.to_radians(),
            range_min: 0.3,
            range_max: 100.0,
            range_noise: 0.015,
        }
    }

    /// Firings per sweep (azimuth columns).
    pub fn columns(&self) -> usize {
        (std::f64::consts::TAU / self.azimuth_resolution).round() as usize
    }

    /// Elevation of ring `ring`, rad (ring 0 is the lowest).
    pub fn elevation(&self, ring: u16) -> f64 {
        if self.rings <= 1 {
            return self.min_elevation;
        }
        let step = (self.max_elevation - self.min_elevation) / f64::from(self.rings - 1);
        self.min_elevation + step * f64::from(ring)
    }

    /// Checks the parameters.
    pub(crate) fn validate(&self) -> Result<(), SimError> {
        check_rate("lidar rate (Hz)", self.rate_hz)?;
        check_noise("lidar range noise (m)", self.range_noise)?;
        let half_pi = std::f64::consts::FRAC_PI_2;
        for (name, e) in [
            ("lidar min elevation (rad)", self.min_elevation),
            ("lidar max elevation (rad)", self.max_elevation),
        ] {
            if !(e.is_finite() && e.abs() < half_pi) {
                return Err(SimError::invalid(name, e, "must lie in (-pi/2, pi/2)"));
            }
        }
        if self.max_elevation < self.min_elevation {
            return Err(SimError::invalid(
                "lidar max elevation (rad)",
                self.max_elevation,
                "must not be below the min elevation",
            ));
        }
        if !(self.azimuth_resolution.is_finite() && self.azimuth_resolution >= 1e-4) {
            return Err(SimError::invalid(
                "lidar azimuth resolution (rad)",
                self.azimuth_resolution,
                "must be at least 1e-4",
            ));
        }
        let points = usize::from(self.rings) * self.columns();
        if self.rings == 0 || points > POINT_CLOUD_CAPACITY {
            return Err(SimError::invalid(
                "lidar rings",
                f64::from(self.rings),
                format!("rings x columns must lie in [1, {POINT_CLOUD_CAPACITY}]"),
            ));
        }
        if !(self.range_min >= 0.0 && self.range_max > self.range_min && self.range_max.is_finite())
        {
            return Err(SimError::invalid(
                "lidar max range (m)",
                self.range_max,
                "must be finite and above the min range (>= 0)",
            ));
        }
        Ok(())
    }
}

/// The spinning lidar, its sweep in progress and its last complete sweep.
pub(crate) struct Lidar {
    config: LidarConfig,
    noise: Noise,
    period_ns: u64,
    /// (cos, sin) of each column's azimuth.
    azimuths: Vec<(f32, f32)>,
    /// (cos, sin) of each ring's elevation.
    elevations: Vec<(f32, f32)>,
    /// Start of the sweep in progress, ns.
    sweep_start_ns: u64,
    /// Columns of the sweep in progress already fired.
    fired: usize,
    /// The sensor's world pose at the previous update.
    last: Option<(u64, Isometry3<f64>)>,
    sweep: Box<PointCloud>,
    /// The last complete sweep.
    pub cloud: Box<PointCloud>,
}

impl std::fmt::Debug for Lidar {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Lidar")
            .field("config", &self.config)
            .field("sweep_start_ns", &self.sweep_start_ns)
            .field("fired", &self.fired)
            .finish_non_exhaustive()
    }
}

impl Lidar {
    /// The lidar of `config` with noise stream `stream` of `seed`.
    pub(crate) fn new(config: LidarConfig, seed: u64, stream: u64) -> Result<Self, SimError> {
        config.validate()?;
        let columns = config.columns();
        let azimuths = (0..columns)
            .map(|k| {
                let a = config.azimuth_resolution * k as f64;
                (a.cos() as f32, a.sin() as f32)
            })
            .collect();
        let elevations = (0..config.rings)
            .map(|r| {
                let e = config.elevation(r);
                (e.cos() as f32, e.sin() as f32)
            })
            .collect();
        Ok(Self {
            period_ns: check_rate("lidar rate (Hz)", config.rate_hz)?,
            config,
            noise: Noise::new(seed, stream),
            azimuths,
            elevations,
            sweep_start_ns: 0,
            fired: 0,
            last: None,
            sweep: PointCloud::new_boxed(),
            cloud: PointCloud::new_boxed(),
        })
    }

    /// Fire time of column `k` of the sweep in progress, ns.
    fn fire_time(&self, k: usize) -> u64 {
        self.sweep_start_ns + (k as u64 * self.period_ns) / self.azimuths.len() as u64
    }

    /// Fires every column due by `now_ns`, the base at `base` (world) now; returns whether a
    /// sweep was completed. Each column is cast from the sensor pose interpolated at its fire
    /// time between the last update and now, so the points of a sweep are taken while the robot
    /// moves. Points are in the sensor frame at their firing, with their time after the sweep's
    /// start (the cloud's stamp), azimuth counter-clockwise from the sensor's x axis.
    pub(crate) fn update(&mut self, world: &PhysicsWorld, now_ns: u64, base: &Pose) -> bool {
        let sensor = base.compose(&self.config.mount);
        let now = Isometry3::from_parts(
            Translation3::from(sensor.translation),
            UnitQuaternion::from_rotation_matrix(&sensor.rotation),
        );
        let (last_ns, last) = self.last.unwrap_or((now_ns, now));
        self.last = Some((now_ns, now));
        let caster = RayCaster::new(world);
        let mut completed = false;
        loop {
            if self.fired == self.azimuths.len() {
                std::mem::swap(&mut self.sweep, &mut self.cloud);
                self.cloud.header = Header {
                    stamp_ns: self.sweep_start_ns,
                    seq: self.cloud.header.seq + 1,
                };
                self.sweep.header = self.cloud.header;
                self.sweep.clear();
                self.sweep_start_ns += self.period_ns;
                self.fired = 0;
                completed = true;
            }
            let t = self.fire_time(self.fired);
            if t > now_ns {
                break;
            }
            let span = now_ns.saturating_sub(last_ns);
            let pose = if span == 0 {
                now
            } else {
                let s = (t.saturating_sub(last_ns)) as f64 / span as f64;
                last.lerp_slerp(&now, s.clamp(0.0, 1.0))
            };
            self.fire_column(&caster, &pose, t);
            self.fired += 1;
        }
        completed
    }

    /// Casts the rings of the next column from the sensor at `pose`.
    fn fire_column(&mut self, caster: &RayCaster<'_>, pose: &Isometry3<f64>, t: u64) {
        let origin = vec_to_rapier(&pose.translation.vector);
        let rotation = rot_to_rapier(&pose.rotation.to_rotation_matrix());
        let (ca, sa) = self.azimuths[self.fired];
        let (min, max) = (self.config.range_min as f32, self.config.range_max as f32);
        let offset = (t - self.sweep_start_ns) as u32;
        for (ring, &(ce, se)) in self.elevations.iter().enumerate() {
            let local = Vector::new(ce * ca, ce * sa, se);
            let Some(range) = caster.range(origin, rotation * local, max) else {
                continue;
            };
            let measured = range + self.noise.gaussian(self.config.range_noise) as f32;
            if measured < min || measured > max {
                continue;
            }
            let p = local * measured;
            // The sweep holds at most rings x columns points, which validation keeps within
            // the capacity, so the push cannot fail.
            let _ = self.sweep.push(CloudPoint {
                position: [p.x, p.y, p.z],
                intensity: 0.0,
                time_offset_ns: offset,
                ring: ring as u16,
            });
        }
    }
}
