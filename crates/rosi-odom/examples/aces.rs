//! Prints the relations metric of 2D odometry on a Carmen log, for scan matching alone
//! (constant-velocity prior), scan matching with the wheel-odometry prior, and the wheel
//! odometry itself: `cargo run --release -p rosi-odom --example aces [-- LOG RELATIONS]`.

use std::collections::BTreeMap;
use std::path::PathBuf;

use rosi_odom::clf::read_clf;
use rosi_odom::odom2d::{MotionPrior2, Odometry2d, Odometry2dConfig};
use rosi_odom::relations::{evaluate_relations, read_relations};
use rosi_odom::run2d::{SHORT_RELATION_S, odometry_from_log};
use rosi_odom::tum::write_tum;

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
        // ACES_OUT=DIR writes each trajectory as DIR/<prior>.tum.
        if let Ok(dir) = std::env::var("ACES_OUT") {
            let f = std::fs::File::create(PathBuf::from(dir).join(format!("{prior:?}.tum")))?;
            write_tum(std::io::BufWriter::new(f), &run.scan_matching)?;
        }
        // Why scans gave no estimate.
        let mut odom = Odometry2d::new(Odometry2dConfig {
            max_range: log.max_range().min(config.max_range),
            ..config.clone()
        });
        let mut reasons = BTreeMap::<String, usize>::new();
        for s in &log.scans {
            if let Err(e) = odom.process(
                s.time,
                &s.ranges,
                s.angle_min,
                s.angle_increment,
                Some(s.odom),
            ) {
                let key = e
                    .to_string()
                    .chars()
                    .filter(|c| !c.is_ascii_digit())
                    .take(70)
                    .collect();
                *reasons.entry(key).or_default() += 1;
            }
        }
        println!(
            "{prior:?}: {} scans, {} without estimate {reasons:?}, {:.3} ms/scan",
            run.scans,
            run.no_estimate,
            1e3 * elapsed / run.scans as f64
        );
        for (name, t) in [
            ("scan matching", &run.scan_matching),
            ("wheel odometry", &run.wheel_odometry),
        ] {
            for (set, max_dt) in [("< 5 s", SHORT_RELATION_S), ("all", f64::INFINITY)] {
                let r = evaluate_relations(t, &relations, max_dt);
                println!(
                    "  {name:<15} {set:<6} n={:<5} trans {:.4} +- {:.4} m  rot {:.3} +- {:.3} deg",
                    r.translation.count,
                    r.translation.mean,
                    r.translation.std,
                    r.rotation.mean.to_degrees(),
                    r.rotation.std.to_degrees()
                );
            }
        }
    }
    Ok(())
}
