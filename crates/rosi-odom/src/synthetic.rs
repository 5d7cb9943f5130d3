//! Analytic test scenes for the 3D odometry: a box-shaped hall with box pillars scanned by a
//! VLP-16-like sensor (16 rings over +-15 deg, 0.2 deg azimuth steps, 10 Hz) that moves during
//! the revolution, with seeded Gaussian range noise. World frame: z up, floor at z = 0.

use nalgebra::{Point3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rosi_kinematics::Pose;

use crate::odom3d::LidarPoint;

/// An axis-aligned box, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Lowest corner.
    pub min: Point3<f64>,
    /// Highest corner.
    pub max: Point3<f64>,
}

impl Aabb {
    /// Entry and exit distances of the ray `o + t d` through the box, if it crosses it.
    fn slab(&self, o: &Point3<f64>, d: &Vector3<f64>) -> Option<(f64, f64)> {
        let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
        for k in 0..3 {
            if d[k].abs() < 1e-12 {
                if o[k] < self.min[k] || o[k] > self.max[k] {
                    return None;
                }
                continue;
            }
            let a = (self.min[k] - o[k]) / d[k];
            let b = (self.max[k] - o[k]) / d[k];
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        (t0 <= t1).then_some((t0, t1))
    }
}

/// A hall: the inside of a box, with solid box pillars.
#[derive(Debug, Clone, PartialEq)]
pub struct Hall {
    /// The hall's interior.
    pub interior: Aabb,
    /// Pillars.
    pub pillars: Vec<Aabb>,
}

impl Hall {
    /// A `length` x `width` x `height` hall from x = -5 m, centred on y = 0, with square
    /// pillars of side `pillar` every `spacing` m along both long walls, 1.5 m from them.
    pub fn new(length: f64, width: f64, height: f64, pillar: f64, spacing: f64) -> Self {
        let interior = Aabb {
            min: Point3::new(-5.0, -0.5 * width, 0.0),
            max: Point3::new(length - 5.0, 0.5 * width, height),
        };
        let count = (length / spacing).floor() as usize;
        let pillars = (0..count)
            .flat_map(|i| {
                let x = -5.0 + spacing * (i as f64 + 0.5);
                [-1.0, 1.0].map(|side| {
                    let y = side * (0.5 * width - 1.5);
                    Aabb {
                        min: Point3::new(x - 0.5 * pillar, y - 0.5 * pillar, 0.0),
                        max: Point3::new(x + 0.5 * pillar, y + 0.5 * pillar, height),
                    }
                })
            })
            .collect();
        Self { interior, pillars }
    }

    /// Distance to the first surface along the ray from `o` (inside the hall) in unit `d`.
    pub fn cast(&self, o: &Point3<f64>, d: &Vector3<f64>) -> Option<f64> {
        let wall = self.interior.slab(o, d).map(|(_, exit)| exit);
        self.pillars
            .iter()
            .filter_map(|b| b.slab(o, d).map(|(entry, _)| entry).filter(|&t| t > 0.0))
            .chain(wall)
            .reduce(f64::min)
    }
}

/// A VLP-16-like spinning LiDAR.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vlp16 {
    /// Rings, evenly spread over the vertical field of view.
    pub rings: usize,
    /// Lowest and highest elevation, rad.
    pub elevation: (f64, f64),
    /// Azimuth step, rad.
    pub azimuth_step: f64,
    /// Revolution period, s.
    pub period: f64,
    /// Standard deviation of the range noise, m.
    pub range_sigma: f64,
    /// Largest range, m.
    pub max_range: f64,
}

impl Default for Vlp16 {
    fn default() -> Self {
        Self {
            rings: 16,
            elevation: (-15f64.to_radians(), 15f64.to_radians()),
            azimuth_step: 0.2f64.to_radians(),
            period: 0.1,
            range_sigma: 0.01,
            max_range: 100.0,
        }
    }
}

impl Vlp16 {
    /// One revolution starting at the scan stamp: `pose_at(t)` is the sensor's world pose `t`
    /// s after the stamp. Points are in the sensor frame at their own time; misses are omitted.
    pub fn scan(&self, hall: &Hall, pose_at: impl Fn(f64) -> Pose, seed: u64) -> Vec<LidarPoint> {
        use rand_distr_free::gaussian;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let steps = (std::f64::consts::TAU / self.azimuth_step).round() as usize;
        let mut out = Vec::with_capacity(steps * self.rings);
        let ring_step = (self.elevation.1 - self.elevation.0) / (self.rings.max(2) - 1) as f64;
        for j in 0..steps {
            let t = self.period * j as f64 / steps as f64;
            let pose = pose_at(t);
            let azimuth = j as f64 * self.azimuth_step;
            for ring in 0..self.rings {
                let e = self.elevation.0 + ring as f64 * ring_step;
                let local = Vector3::new(e.cos() * azimuth.cos(), e.cos() * azimuth.sin(), e.sin());
                let origin = Point3::from(pose.translation);
                let Some(range) = hall.cast(&origin, &pose.transform_vector(&local)) else {
                    continue;
                };
                let r = range + self.range_sigma * gaussian(&mut rng);
                if range > self.max_range || r <= 0.0 {
                    continue;
                }
                out.push(LidarPoint {
                    position: Point3::from(local * r).cast::<f32>(),
                    time: t as f32,
                    ring: ring as u16,
                });
            }
        }
        out
    }
}

/// A standard normal sample (Box-Muller), so the library needs no distribution crate.
mod rand_distr_free {
    use rand::RngExt;

    pub fn gaussian(rng: &mut impl RngExt) -> f64 {
        let u1: f64 = rng.random_range(f64::EPSILON..1.0);
        let u2: f64 = rng.random();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}
