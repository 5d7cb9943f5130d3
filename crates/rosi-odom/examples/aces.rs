//! The relations metric of 2D odometry on a Carmen log for both motion priors (the constant
//! velocity of scan matching alone, and the wheel odometry), beside the wheel odometry itself
//! (as logged, and synchronised with the scans), over all relations and over each half of them
//! (split by `t1`), with the time per scan, the reasons of scans without estimate, and a check
//! of the laser latency that needs no ground truth, and the ground truth's own inconsistency
//! (`triangle_inconsistency`), and a second check of it: each short relation's own two scans
//! aligned directly, started at the ground truth ([`direct_alignment`]), and the split of the
//! short relations' disagreement into the spreads of the ground truth, scan matching alone and
//! the wheel odometry (`three_cornered_hat`):
//! `cargo run --release -p rosi-odom --example aces [-- LOG RELATIONS]`.
//! `rosi-cli odom` runs the default (wheel-odometry prior) and also writes the trajectories.

use std::path::PathBuf;

use nalgebra::Vector2;
use rosi_kinematics::Pose2;
use rosi_odom::clf::{ClfLog, read_clf};
use rosi_odom::icp2d::{LineMap2, PosePrior2, match_scan};
use rosi_odom::noise_split::three_cornered_hat;
use rosi_odom::odom2d::{MotionPrior2, Odometry2dConfig};
use rosi_odom::relations::{Relation, read_relations, triangle_inconsistency};
use rosi_odom::run2d::{
    LASER_LATENCY_S, RelationsSummary, SHORT_RELATION_S, calibrate_laser_offset,
    heading_disagreement, laser_points, odometry_from_log, relations_started_later,
    synchronised_wheel_odometry,
};
use rosi_odom::se2;
use rosi_odom::trajectory::Trajectory;

/// Mean translational distances over the short relations of [`direct_alignment`], m.
struct DirectAlignment {
    /// Relations whose two scans were aligned.
    count: usize,
    /// From the alignment to the ground truth.
    to_truth: f64,
    /// From the alignment to the synchronised wheel odometry (in the laser frame).
    to_wheels: f64,
    /// From the synchronised wheel odometry to the ground truth.
    wheels_to_truth: f64,
}

/// A check of the ground truth that does not involve the odometry: for each relation under
/// [`SHORT_RELATION_S`], the scan at `t2` is registered directly on the scan at `t1`
/// (point-to-line ICP, no prior), started at the ground truth itself, and its end is compared
/// with the ground truth and with the wheel odometry (an independent sensor, moved into the
/// laser frame by `offset`). Where the two scans fix the relation better than the ground truth
/// does, the alignment leaves the ground truth and ends nearer the wheels.
fn direct_alignment(
    log: &ClfLog,
    relations: &[Relation],
    wheels: &Trajectory,
    offset: Vector2<f64>,
    config: &Odometry2dConfig,
) -> DirectAlignment {
    let points = laser_points(log, config);
    let scan_at = |t: f64| {
        log.scans
            .iter()
            .find(|s| (s.time - t).abs() < 1e-4)
            .map(&points)
    };
    let distance = |a: &Pose2, b: &Pose2| (a.x - b.x).hypot(a.y - b.y);
    let (mut count, mut to_truth, mut to_wheels, mut wheels_to_truth) = (0, 0.0, 0.0, 0.0);
    for r in relations.iter().filter(|r| r.within(SHORT_RELATION_S)) {
        let (Some(first), Some(second), Some(w1), Some(w2)) = (
            scan_at(r.t1),
            scan_at(r.t2),
            wheels.at(r.t1),
            wheels.at(r.t2),
        ) else {
            continue;
        };
        let truth = r.delta.planar();
        let Some(aligned) = LineMap2::new(first, config.normal_neighbours, config.normal_radius)
            .and_then(|map| {
                match_scan(
                    &map,
                    &second,
                    &PosePrior2::initial_guess(truth),
                    &config.icp,
                )
                .ok()
            })
        else {
            continue;
        };
        let wheel = se2::between_mounted(&w1.planar(), &w2.planar(), &offset);
        count += 1;
        to_truth += distance(&aligned.pose, &truth);
        to_wheels += distance(&aligned.pose, &wheel);
        wheels_to_truth += distance(&wheel, &truth);
    }
    let n = count.max(1) as f64;
    DirectAlignment {
        count,
        to_truth: to_truth / n,
        to_wheels: to_wheels / n,
        wheels_to_truth: wheels_to_truth / n,
    }
}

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
    let mut relations = read_relations(&rel_path)?;
    relations.sort_by(|a, b| a.t1.total_cmp(&b.t1));
    let (first, second) = relations.split_at(relations.len() / 2);
    let synchronised = synchronised_wheel_odometry(&log, LASER_LATENCY_S);
    let offset = calibrate_laser_offset(&log, &Odometry2dConfig::default())
        .ok_or("too few turns to calibrate the laser offset")?;
    println!(
        "laser offset calibrated from the log: ({:.4}, {:.4}) m",
        offset.x, offset.y
    );
    let triangles = triangle_inconsistency(&relations);
    println!(
        "ground truth's own inconsistency over {} triangles a->b, b->c, a->c: \
         {:.4} +- {:.4} m, {:.3} deg (with equal independent errors, one relation's is \
         about 1/sqrt(3) of it)",
        triangles.translation.count,
        triangles.translation.mean,
        triangles.translation.std,
        triangles.rotation.mean.to_degrees()
    );
    let direct = direct_alignment(
        &log,
        &relations,
        &synchronised,
        offset,
        &Odometry2dConfig::default(),
    );
    println!(
        "each short relation's two scans aligned directly, started at the ground truth \
         (n={}): {:.4} m from the ground truth, {:.4} m from the synchronised wheel odometry, \
         which is {:.4} m from the ground truth\n",
        direct.count, direct.to_truth, direct.to_wheels, direct.wheels_to_truth
    );
    for prior in [MotionPrior2::ConstantVelocity, MotionPrior2::WheelOdometry] {
        let config = Odometry2dConfig {
            prior,
            laser_offset: offset,
            ..Odometry2dConfig::default()
        };
        let start = std::time::Instant::now();
        let run = odometry_from_log(&log, &config);
        let elapsed = start.elapsed().as_secs_f64();
        println!(
            "{prior:?} prior: {} scans, {} without estimate {:?}, {:.3} ms/scan",
            run.scans,
            run.no_estimate,
            run.no_estimate_reasons,
            1e3 * elapsed / run.scans as f64
        );
        for (set, rel) in [
            ("all relations", &relations[..]),
            ("first half", first),
            ("second half", second),
        ] {
            let mut text = String::new();
            for (name, trajectory) in [
                ("scan matching", &run.scan_matching),
                ("wheel odometry", &run.wheel_odometry),
                ("wheel, synced", &synchronised),
            ] {
                RelationsSummary::evaluate(trajectory, rel).write(&mut text, name)?;
            }
            println!(
                "{set} (t1 {:.0}..{:.0} s):\n{text}",
                rel[0].t1,
                rel[rel.len() - 1].t1
            );
        }
        // The same run started 1-4 scans later: how much of the figures is chance.
        let spread: Vec<String> = (1..=4)
            .map(|skip| {
                let r = relations_started_later(&log, &config, &relations, skip);
                format!(
                    "{:.4} m / {:.3} m",
                    r.short.translation.mean, r.all.translation.mean
                )
            })
            .collect();
        println!(
            "started 1, 2, 3, 4 scans later (short / all translation): {}\n",
            spread.join(", ")
        );
        if prior == MotionPrior2::ConstantVelocity {
            let lags: Vec<String> = (0..=10)
                .filter_map(|k| {
                    let lag = 0.02 * f64::from(k);
                    heading_disagreement(&log, &run.scan_matching, lag)
                        .map(|d| format!("{lag:.2} s {:.3}", d.to_degrees()))
                })
                .collect();
            println!(
                "laser latency check (used {LASER_LATENCY_S} s): mean |heading increment of \
                 scan matching alone - of the wheel odometry lagged by|, deg:\n{}\n",
                lags.join(", ")
            );
            // Scan matching alone is independent of the wheels: the three-cornered hat splits
            // the short relations' disagreement into the spread of each measurement.
            for (name, wheels) in [
                ("wheel odometry", &run.wheel_odometry),
                ("wheel, synced", &synchronised),
            ] {
                if let Some(split) =
                    three_cornered_hat(&run.scan_matching, wheels, &relations, SHORT_RELATION_S)
                {
                    let mut text = String::new();
                    split.write(&mut text, ["ground truth", "scan matching", name])?;
                    print!("{text}");
                }
            }
        }
    }
    Ok(())
}
