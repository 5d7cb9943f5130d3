//! 3D LiDAR odometry on one revolution at a time: drop bad points, thin, deskew with the
//! current velocity, voxel-downsample, predict with constant velocity (with the IMU's rotation
//! and the wheel odometry's translation when given), register against the voxel local map,
//! update the map. The measured parts of the prediction weigh on the registration as a
//! Gaussian prior and alone carry the directions the scene leaves free (along a hall, along a
//! rail); without a measurement for those the revolution gives no estimate.
//!
//! Frames: points are in the sensor frame; the output pose is the sensor's pose in the
//! odometry frame (the sensor frame of the first scan); the twist is the sensor's body twist
//! (its own frame). Units m, s, rad.

use nalgebra::{Point3, Rotation3, Vector3};
use rosi_kinematics::{Pose, Twist, rotation_vector};

use crate::deskew::{deskew, motion};
use crate::icp3d::{AdaptiveThreshold, Icp3dConfig, MeasuredPrior, RegistrationError, register};
use crate::local_map::VoxelMap;
use crate::voxel::{voxel_downsample, voxel_firsts};
use crate::wheel_scale::{WheelScale, WheelScaleConfig};

/// One LiDAR return.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidarPoint {
    /// Position in the sensor frame, m.
    pub position: Point3<f32>,
    /// Time of the return relative to the scan stamp, s.
    pub time: f32,
    /// Laser ring (0 = lowest beam); carried along, not needed by the core.
    pub ring: u16,
}

/// Parameters of [`Odometry3d`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Odometry3dConfig {
    /// Edge of the map voxels, m.
    pub voxel_size: f64,
    /// Scans are downsampled at this for registration, m.
    pub registration_voxel: f64,
    /// Returns nearer than this are dropped (the robot itself), m.
    pub min_range: f64,
    /// Returns farther than this are dropped, and map voxels farther than it from the sensor
    /// are removed, m.
    pub max_range: f64,
    /// Most points in a map voxel.
    pub max_points_per_voxel: usize,
    /// Least distance between two points of a map voxel, m; scans are downsampled at it
    /// before they enter the map.
    pub min_point_distance: f64,
    /// Sigma of the prior error before any sample, m.
    pub initial_sigma: f64,
    /// Floor of the adaptive sigma, m.
    pub min_sigma: f64,
    /// Ceiling of the adaptive sigma, m (bounds the correspondence search).
    pub max_sigma: f64,
    /// Prior errors below this are not sampled by the adaptive threshold, m.
    pub min_motion: f64,
    /// Fewest valid returns of a scan.
    pub min_points: usize,
    /// Deskew the scans with the current velocity.
    pub deskew: bool,
    /// Standard deviation of the wheel odometry's translation per revolution: this fraction of
    /// the distance plus the floor (m). Tracks slip, most while turning and climbing: 10 % and
    /// 5 mm.
    pub wheel_sigma: (f64, f64),
    /// Standard deviation of the IMU's rotation per revolution, rad: 0.002 rad, the noise of
    /// one orientation reading of the simulated IMU (a gyro-integrated rotation over 0.1 s is
    /// better). A looser prior let the few points of a step's face turn the yaw by 8 degrees
    /// over the step scenario.
    pub imu_sigma: f64,
    /// The online calibration of the wheel odometry's scale, where the points fix the motion
    /// along it ([`crate::wheel_scale`]).
    pub wheel_scale: WheelScaleConfig,
    /// Registration parameters.
    pub icp: Icp3dConfig,
}

impl Default for Odometry3dConfig {
    fn default() -> Self {
        Self {
            voxel_size: 1.0,
            registration_voxel: 0.5,
            min_range: 0.5,
            max_range: 60.0,
            max_points_per_voxel: 40,
            min_point_distance: 0.1,
            initial_sigma: 0.1,
            max_sigma: 0.15,
            min_sigma: 0.05,
            min_motion: 0.01,
            min_points: 100,
            icp: Icp3dConfig::default(),
            deskew: true,
            wheel_sigma: (0.1, 0.005),
            imu_sigma: 0.002,
            wheel_scale: WheelScaleConfig::default(),
        }
    }
}

/// Counts of a processed scan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ScanStats {
    /// Points given.
    pub input: usize,
    /// NaN or infinite points (or times) dropped.
    pub non_finite: usize,
    /// Points outside `[min_range, max_range]` dropped.
    pub out_of_range: usize,
    /// Points used for registration after downsampling.
    pub registered: usize,
    /// Correspondences in the last ICP iteration.
    pub correspondences: usize,
    /// ICP iterations.
    pub iterations: usize,
    /// Directions the geometry left free, carried by the measured prior.
    pub prior_directions: usize,
}

/// The sensor's motion since the previous revolution's middle as other sensors measured it,
/// in the sensor frame of the previous revolution: the rotation from the IMU, the translation
/// (m) from the wheel odometry. A part given replaces the constant-velocity guess of the
/// prior and weighs on the registration with its standard deviation
/// ([`Odometry3dConfig::wheel_sigma`], [`Odometry3dConfig::imu_sigma`]), so it carries the
/// directions the scan's geometry leaves free.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MeasuredMotion {
    /// Rotation of the sensor frame (IMU).
    pub rotation: Option<Rotation3<f64>>,
    /// Translation of the sensor, m (wheel odometry).
    pub translation: Option<Vector3<f64>>,
}

impl MeasuredMotion {
    /// Only the rotation measured.
    pub fn rotation(rotation: Rotation3<f64>) -> Self {
        Self {
            rotation: Some(rotation),
            translation: None,
        }
    }
}

/// A scan's estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate3 {
    /// Time the pose refers to, s: the stamp plus the middle of the revolution's point times.
    pub time: f64,
    /// Sensor pose in the odometry frame.
    pub pose: Pose,
    /// Sensor body twist (linear m/s and angular rad/s, sensor frame).
    pub twist: Twist,
    /// The factor applied to this revolution's wheel translation (1 without calibration).
    pub wheel_scale: f64,
    /// What was done.
    pub stats: ScanStats,
}

/// Why a scan gave no estimate (the state is left as it was).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NoEstimate3 {
    /// Too few valid returns.
    #[error("only {valid} valid points ({non_finite} non-finite dropped)")]
    TooFewPoints {
        /// Valid returns.
        valid: usize,
        /// Non-finite points dropped.
        non_finite: usize,
    },
    /// The scan stamp is NaN or infinite.
    #[error("scan stamp {stamp} s is not finite")]
    NonFiniteStamp {
        /// The stamp given, s.
        stamp: f64,
    },
    /// The measured motion (IMU rotation, wheel translation) has a NaN or infinite entry (the
    /// state is left as it was).
    #[error("measured motion not finite: rotation {rotation:?}, translation {translation:?}")]
    NonFiniteMotion {
        /// The rotation given.
        rotation: Option<Rotation3<f64>>,
        /// The translation given, m.
        translation: Option<Vector3<f64>>,
    },
    /// The scan time does not increase.
    #[error("scan time {stamp} s is not after the previous {previous} s")]
    TimeNotIncreasing {
        /// This scan's time (stamp plus mid-revolution), s.
        stamp: f64,
        /// The previous stamp, s.
        previous: f64,
    },
    /// Registration failed.
    #[error("registration failed: {0}")]
    Registration(#[from] RegistrationError),
}

/// The 3D odometry state.
#[derive(Debug, Clone)]
pub struct Odometry3d {
    config: Odometry3dConfig,
    map: VoxelMap,
    threshold: AdaptiveThreshold,
    last: Option<(f64, Pose)>,
    twist: Twist,
    wheel_scale: Option<WheelScale>,
}

impl Odometry3d {
    /// A new odometry; the first scan defines the odometry frame.
    pub fn new(config: Odometry3dConfig) -> Self {
        Self {
            map: VoxelMap::new(
                config.voxel_size,
                config.max_points_per_voxel,
                config.min_point_distance,
            ),
            threshold: AdaptiveThreshold::new(
                config.initial_sigma,
                config.min_sigma,
                config.min_motion,
                config.max_range,
            ),
            wheel_scale: (config.wheel_scale.enabled)
                .then(|| WheelScale::new(config.wheel_scale.clone())),
            config,
            last: None,
            twist: Twist::default(),
        }
    }

    /// The last pose, if any scan was accepted.
    pub fn pose(&self) -> Option<Pose> {
        self.last.map(|(_, p)| p)
    }

    /// The local map.
    pub fn map(&self) -> &VoxelMap {
        &self.map
    }

    /// Processes one revolution stamped `stamp` (s; point times are relative to it); the
    /// estimate refers to the middle of the revolution. `measured` is the motion since the
    /// previous accepted revolution as other sensors saw it (default: none, scan matching
    /// alone); a non-finite stamp or measured motion is refused, the state left as it was.
    pub fn process(
        &mut self,
        stamp: f64,
        points: &[LidarPoint],
        measured: MeasuredMotion,
    ) -> Result<Estimate3, NoEstimate3> {
        if !stamp.is_finite() {
            return Err(NoEstimate3::NonFiniteStamp { stamp });
        }
        let rotation_ok = measured
            .rotation
            .is_none_or(|r| r.matrix().iter().all(|v| v.is_finite()));
        let translation_ok = measured
            .translation
            .is_none_or(|t| t.iter().all(|v| v.is_finite()));
        if !(rotation_ok && translation_ok) {
            return Err(NoEstimate3::NonFiniteMotion {
                rotation: measured.rotation,
                translation: measured.translation,
            });
        }
        let c = &self.config;
        let mut stats = ScanStats {
            input: points.len(),
            ..ScanStats::default()
        };
        let mut valid = Vec::with_capacity(points.len());
        let mut times = Vec::with_capacity(points.len());
        for p in points {
            let q = p.position.cast::<f64>();
            if !(q.coords.iter().all(|v| v.is_finite()) && p.time.is_finite()) {
                stats.non_finite += 1;
                continue;
            }
            let r = q.coords.norm();
            if r < c.min_range || r > c.max_range {
                stats.out_of_range += 1;
                continue;
            }
            valid.push(q);
            times.push(p.time as f64);
        }
        if valid.len() < c.min_points {
            return Err(NoEstimate3::TooFewPoints {
                valid: valid.len(),
                non_finite: stats.non_finite,
            });
        }
        // Deskew to the middle of the revolution: the cloud's centroid then does not move with
        // an error of the velocity, which would otherwise feed back into the next velocity.
        let (t_min, t_max) = times
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| {
                (a.min(t), b.max(t))
            });
        let t_mid = 0.5 * (t_min + t_max);
        let time = stamp + t_mid;
        let dt = match self.last {
            Some((previous, _)) if time.is_nan() || time <= previous => {
                return Err(NoEstimate3::TimeNotIncreasing {
                    stamp: time,
                    previous,
                });
            }
            Some((previous, _)) => time - previous,
            None => 0.0,
        };
        // Thin the revolution to the map's resolution first (the first return in every
        // `min_point_distance` voxel, by its raw position: the motion during a revolution
        // moves points by a few centimetres), so that deskewing and downsampling handle a
        // fraction of it.
        let (valid, times): (Vec<Point3<f64>>, Vec<f64>) =
            voxel_firsts(&valid, c.min_point_distance)
                .map(|i| (valid[i], times[i] - t_mid))
                .unzip();
        let deskewed = if c.deskew {
            deskew(&valid, &times, &self.twist)
        } else {
            valid.clone()
        };
        let source = voxel_downsample(&deskewed, c.registration_voxel);
        stats.registered = source.len();
        let Some((_, last_pose)) = self.last else {
            self.map.add(&deskewed);
            self.last = Some((time, Pose::identity()));
            return Ok(Estimate3 {
                time,
                pose: Pose::identity(),
                twist: Twist::default(),
                wheel_scale: self.current_wheel_scale(),
                stats,
            });
        };
        let mut step = motion(&self.twist, dt);
        if let Some(r) = measured.rotation {
            step.rotation = r;
        }
        let wheel_scale = self.current_wheel_scale();
        let wheels = measured.translation.map(|t| wheel_scale * t);
        if let Some(t) = wheels {
            step.translation = t;
        }
        let predicted = last_pose.compose(&step);
        let sigma = self.threshold.sigma().min(c.max_sigma);
        let wheel_sigma = wheels.map(|t| c.wheel_sigma.0 * t.norm() + c.wheel_sigma.1);
        let reg = register(
            &self.map,
            &source,
            predicted,
            3.0 * sigma,
            sigma / 3.0,
            &c.icp,
            MeasuredPrior {
                translation_sigma: wheel_sigma,
                rotation_sigma: measured.rotation.map(|_| c.imu_sigma),
            },
        )?;
        if let (Some(scale), Some(t), Some(sigma)) =
            (&mut self.wheel_scale, measured.translation, wheel_sigma)
        {
            // In the update's coordinates (map axes), as the covariance.
            scale.update(
                &(last_pose.rotation * t),
                &(reg.pose.translation - last_pose.translation),
                &reg.covariance.fixed_view::<3, 3>(0, 0).into_owned(),
                sigma * sigma,
            );
        }
        stats.correspondences = reg.correspondences;
        stats.iterations = reg.iterations;
        stats.prior_directions = reg.prior_directions;
        self.threshold
            .update(&predicted.inverse().compose(&reg.pose));
        let delta = last_pose.inverse().compose(&reg.pose);
        self.twist = Twist::new(
            delta.translation / dt,
            rotation_vector(&delta.rotation) / dt,
        );
        // Into the map, deskewed with this scan's own velocity.
        let fresh = if c.deskew {
            deskew(&valid, &times, &self.twist)
        } else {
            deskewed
        };
        let world: Vec<Point3<f64>> = fresh
            .iter()
            .map(|p| Point3::from(reg.pose.transform_point(&p.coords)))
            .collect();
        self.map.add(&world);
        self.map
            .remove_far(&Point3::from(reg.pose.translation), self.config.max_range);
        self.last = Some((time, reg.pose));
        Ok(Estimate3 {
            time,
            pose: reg.pose,
            twist: self.twist,
            wheel_scale,
            stats,
        })
    }

    /// The factor for the wheel translation now: the calibration's, or 1 without one.
    pub fn current_wheel_scale(&self) -> f64 {
        self.wheel_scale.as_ref().map_or(1.0, WheelScale::scale)
    }
}
