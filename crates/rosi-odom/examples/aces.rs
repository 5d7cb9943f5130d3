//! The relations metric of 2D odometry on a Carmen log for both motion priors (the constant
//! velocity of scan matching alone, and the wheel odometry), beside the wheel odometry itself,
//! with the time per scan and the reasons of scans without estimate:
//! `cargo run --release -p rosi-odom --example aces [-- LOG RELATIONS]`.
//! `rosi-cli odom` runs the default (wheel-odometry prior) and also writes the trajectories.

use std::path::PathBuf;

use rosi_odom::clf::read_clf;
use rosi_odom::odom2d::{MotionPrior2, Odometry2dConfig};
use rosi_odom::relations::read_relations;
use rosi_odom::run2d::{RelationsSummary, odometry_from_log};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/radish");
    let mut args = std::env::args().skip(1);
    let log_path = args
        .next()
        .map(PathBuf::from)
        .unwrap_or(data.join("aces.clf.bz2"));
    let rel_path = args
        .next()
        .map(PathBuf::from)
        .unwrap_or(data.join("aces.relations"));
    let log = read_clf(&log_path)?;
    let relations = read_relations(&rel_path)?;
    for prior in [MotionPrior2::ConstantVelocity, MotionPrior2::WheelOdometry] {
        let config = Odometry2dConfig {
            prior,
            ..Odometry2dConfig::default()
        };
        let start = std::time::Instant::now();
        let run = odometry_from_log(&log, &config);
        let elapsed = start.elapsed().as_secs_f64();
        let mut text = String::new();
        RelationsSummary::evaluate(&run.scan_matching, &relations)
            .write(&mut text, "scan matching")?;
        RelationsSummary::evaluate(&run.wheel_odometry, &relations)
            .write(&mut text, "wheel odometry")?;
        println!(
            "{prior:?} prior: {} scans, {} without estimate {:?}, {:.3} ms/scan\n{text}",
            run.scans,
            run.no_estimate,
            run.no_estimate_reasons,
            1e3 * elapsed / run.scans as f64
        );
    }
    Ok(())
}
