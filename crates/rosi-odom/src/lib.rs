//! LiDAR scan-matching odometry (2D and 3D), the laser obstacle profile and trajectory
//! evaluation for ROSI.
//!
//! Frames follow REP 103 (x forward, y left, z up), units are SI, angles radians; poses are
//! [`rosi_kinematics::Pose`] / [`rosi_kinematics::Pose2`]. The cores take plain slices of points
//! and do no I/O; the only I/O is in the explicit readers and writers ([`clf`], [`relations`],
//! [`tum`]), the offline runner [`run2d`] and the bus node [`node`].
//!
//! - 2D: [`clf`] reads Carmen logs, [`icp2d`] is point-to-line ICP, [`correlative`] the
//!   search of a window of poses that seeds it without wheel odometry, [`odom2d`] the keyframe
//!   odometry, [`run2d`] runs it on a log and writes the trajectory and metrics.
//! - Evaluation: [`trajectory`], [`tum`], [`metrics`] (APE, RPE), [`relations`], and
//!   [`noise_split`], the ground truth's own share of a relations score.
//! - Obstacle profile: [`profile`] (laser points in base_link, obstacle estimate) on [`ransac`].
//! - 3D: [`odom3d`] (the pipeline) on [`deskew`], [`voxel`], [`local_map`] and [`icp3d`];
//!   [`synthetic`] scans an analytic hall for tests and benches; [`node`] runs it on the bus,
//!   with the IMU and the wheels ([`wheel`]) for its prior, both kept in a [`history`].

pub mod clf;
pub mod config;
pub mod config2d;
pub mod config3d;
pub mod correlative;
pub mod deskew;
pub mod error;
pub mod history;
pub mod icp2d;
pub mod icp3d;
pub mod local_map;
pub mod metrics;
pub mod node;
pub mod noise_split;
pub mod odom2d;
pub mod odom3d;
pub mod profile;
pub mod ransac;
pub mod relations;
pub mod run2d;
pub mod se2;
pub mod synthetic;
pub mod trajectory;
pub mod tum;
pub mod voxel;
pub mod wheel;
pub mod wheel_scale;

pub use error::OdomError;
