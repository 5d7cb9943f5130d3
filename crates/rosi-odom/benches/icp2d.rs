//! 2D scan matching per scan on the real `aces` log: every `Odometry2d::process` (scan-to-local-
//! map point-to-line ICP, keyframe map updates included) timed on its own, with the default
//! wheel-odometry prior at the scans' acquisition times and without the wheels (constant
//! velocity, each scan placed by the correlative search first).
//!
//! Prints, per prior, the median, mean, 90th and 99th percentiles and the largest time per scan,
//! over the whole log and over its first 1000 scans. A scan's time is the median of its times
//! in `--passes` runs of the log (default 5), each from a fresh state, the two priors' runs
//! taking turns: the runs are deterministic, so each pass does the same work at each scan, and
//! the median sets aside a pass preempted on a shared machine. Where the time goes varies from
//! scan to scan (a keyframe remakes the map, a failed match searches the headings), so these
//! are quantiles over scans, not over repetitions of one scan.
//!
//! `taskset -c 0 cargo bench -p rosi-odom --bench icp2d [-- --passes N]`; skips without the data.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use rosi_kinematics::Pose2;
use rosi_odom::clf::read_clf;
use rosi_odom::odom2d::{MotionPrior2, Odometry2d, Odometry2dConfig};
use rosi_odom::run2d::{LASER_LATENCY_S, acquisition_odometry};

/// The time of each scan in one run of the log, ms.
fn run_times(
    config: &Odometry2dConfig,
    scans: &[rosi_odom::clf::LaserScan2],
    odometry: &[Option<Pose2>],
) -> Vec<f64> {
    let mut odom = Odometry2d::new(config.clone());
    scans
        .iter()
        .zip(odometry)
        .map(|(s, &o)| {
            let start = Instant::now();
            let out = odom.process(s.time, &s.ranges, s.angle_min, s.angle_increment, o);
            let elapsed = start.elapsed();
            std::hint::black_box(out).ok();
            1e3 * elapsed.as_secs_f64()
        })
        .collect()
}

/// `median mean p90 p99 max` of `times` (ms), as a table row.
fn row(times: &[f64]) -> String {
    let mut sorted = times.to_vec();
    sorted.sort_by(f64::total_cmp);
    let q = |f: f64| sorted[((sorted.len() - 1) as f64 * f).round() as usize];
    let mean = sorted.iter().sum::<f64>() / sorted.len() as f64;
    format!(
        "{:>7.3} {:>7.3} {:>7.3} {:>7.3} {:>8.3}",
        q(0.5),
        mean,
        q(0.9),
        q(0.99),
        q(1.0)
    )
}

/// `--passes N`. Other arguments are left alone with a note: `cargo bench -p rosi-odom -- ...`
/// hands the criterion benches' options (and `--bench`) to this one too.
fn passes() -> Result<usize, String> {
    let mut passes = 5;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--passes" => {
                passes = args
                    .next()
                    .and_then(|v| v.parse().ok())
                    .filter(|&n| n > 0)
                    .ok_or("--passes needs a positive count")?;
            }
            "--bench" => {}
            other => eprintln!("icp2d bench: {other} left alone (this bench takes --passes N)"),
        }
    }
    Ok(passes)
}

fn main() -> ExitCode {
    let passes = match passes() {
        Ok(n) => n,
        Err(e) => {
            eprintln!("icp2d bench: {e}");
            return ExitCode::from(2);
        }
    };
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/radish/aces.clf.bz2");
    let log = match read_clf(&path) {
        Ok(log) if !log.scans.is_empty() => log,
        _ => {
            eprintln!("skipped: {} is absent or has no scans", path.display());
            return ExitCode::SUCCESS;
        }
    };
    let (odometry, _) = acquisition_odometry(&log, LASER_LATENCY_S);
    let wheels: Vec<Option<Pose2>> = odometry.into_iter().map(Some).collect();
    let laser_only = vec![None; log.scans.len()];
    println!(
        "aces, {} scans, median of {passes} passes per scan, ms per scan:",
        log.scans.len()
    );
    println!(
        "{:<40} {:>7} {:>7} {:>7} {:>7} {:>8}",
        "", "median", "mean", "p90", "p99", "max"
    );
    let max_range = log.max_range().min(Odometry2dConfig::default().max_range);
    let benches = [
        ("odom2d_scan_aces", MotionPrior2::WheelOdometry, &wheels),
        (
            "odom2d_scan_aces_laser_only",
            MotionPrior2::ConstantVelocity,
            &laser_only,
        ),
    ]
    .map(|(name, prior, odometry)| {
        let config = Odometry2dConfig {
            prior,
            max_range,
            ..Odometry2dConfig::default()
        };
        (name, config, odometry)
    });
    // The passes of the two priors take turns, so that a slow spell of a shared machine falls
    // on both.
    let mut runs: Vec<Vec<Vec<f64>>> = vec![Vec::new(); benches.len()];
    for _ in 0..passes {
        for ((_, config, odometry), r) in benches.iter().zip(&mut runs) {
            r.push(run_times(config, &log.scans, odometry));
        }
    }
    for ((name, _, _), runs) in benches.iter().zip(&runs) {
        let times: Vec<f64> = (0..log.scans.len())
            .map(|k| {
                let mut t: Vec<f64> = runs.iter().map(|r| r[k]).collect();
                t.sort_by(f64::total_cmp);
                t[t.len() / 2]
            })
            .collect();
        let first = times.len().min(1000);
        println!(
            "{:<40} {}",
            format!("{name}, first {first}"),
            row(&times[..first])
        );
        println!("{:<40} {}", format!("{name}, all"), row(&times));
    }
    ExitCode::SUCCESS
}
