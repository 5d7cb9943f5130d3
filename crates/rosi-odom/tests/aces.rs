//! The relations metric on the real `aces` log (Radish), scan matching alone and with the
//! wheel-odometry prior, beside the wheel odometry itself.

use std::path::PathBuf;

use rosi_odom::clf::read_clf;
use rosi_odom::odom2d::{MotionPrior2, Odometry2dConfig};
use rosi_odom::relations::{evaluate_relations, read_relations};
use rosi_odom::run2d::{ClfOdometryOptions, SHORT_RELATION_S, odometry_from_log, run_clf_odometry};

fn radish() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/radish");
    if dir.join("aces.clf.bz2").exists() {
        Some(dir)
    } else {
        eprintln!("skipped: {} is absent", dir.display());
        None
    }
}

/// Scan matching with the wheel-odometry prior, no loop closure. The targets (short
/// relations below 0.03 m and 0.5 deg) are not all met yet: this checks what is, with margin —
/// below 0.035 m and 0.5 deg on the short relations, and better than the wheel odometry in
/// both; on all relations better than the wheel odometry in rotation.
/// `cargo run --release -p rosi-odom --example aces` prints every figure.
#[test]
fn aces_scan_matching_beats_wheel_odometry() {
    let Some(dir) = radish() else { return };
    let log = read_clf(&dir.join("aces.clf.bz2")).expect("aces log");
    assert_eq!(log.scans.len(), 7374);
    let relations = read_relations(&dir.join("aces.relations")).expect("relations");
    let config = Odometry2dConfig {
        prior: MotionPrior2::WheelOdometry,
        ..Odometry2dConfig::default()
    };
    let run = odometry_from_log(&log, &config);
    let short = evaluate_relations(&run.scan_matching, &relations, SHORT_RELATION_S);
    let all = evaluate_relations(&run.scan_matching, &relations, f64::INFINITY);
    let wheel_short = evaluate_relations(&run.wheel_odometry, &relations, SHORT_RELATION_S);
    let wheel_all = evaluate_relations(&run.wheel_odometry, &relations, f64::INFINITY);
    println!(
        "scan matching: no estimate {} of {}; short n={} {:.4} m {:.3} deg; all n={} {:.4} m {:.3} deg",
        run.no_estimate,
        run.scans,
        short.translation.count,
        short.translation.mean,
        short.rotation.mean.to_degrees(),
        all.translation.count,
        all.translation.mean,
        all.rotation.mean.to_degrees(),
    );
    println!(
        "wheel odometry: short {:.4} m {:.3} deg; all {:.4} m {:.3} deg",
        wheel_short.translation.mean,
        wheel_short.rotation.mean.to_degrees(),
        wheel_all.translation.mean,
        wheel_all.rotation.mean.to_degrees(),
    );
    assert_eq!((short.skipped, all.skipped), (0, 0));
    assert!(
        run.no_estimate < 20,
        "{} scans without estimate",
        run.no_estimate
    );
    assert!(short.translation.mean < 0.035, "{short:?}");
    assert!(short.rotation.mean.to_degrees() < 0.5, "{short:?}");
    assert!(short.translation.mean < wheel_short.translation.mean);
    assert!(short.rotation.mean < wheel_short.rotation.mean);
    assert!(
        all.rotation.mean < wheel_all.rotation.mean,
        "{all:?} vs {wheel_all:?}"
    );
}

#[test]
fn run_writes_trajectories_and_metrics() {
    let Some(dir) = radish() else { return };
    // A short slice of the log keeps this test quick.
    let text = {
        use std::io::Read;
        let mut s = String::new();
        bzip2::read::MultiBzDecoder::new(
            std::fs::File::open(dir.join("aces.clf.bz2")).expect("open"),
        )
        .read_to_string(&mut s)
        .expect("decompress");
        s.lines().take(600).collect::<Vec<_>>().join("\n")
    };
    let tmp = std::env::temp_dir().join(format!("rosi-odom-run-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).expect("tmp");
    let input = tmp.join("slice.clf");
    std::fs::write(&input, text).expect("write slice");
    let options = ClfOdometryOptions {
        relations: Some(dir.join("aces.relations")),
        ..Default::default()
    };
    let report = run_clf_odometry(&input, &tmp.join("out"), &options).expect("run");
    let tum = std::fs::read_to_string(&report.trajectory).expect("tum");
    assert_eq!(tum.lines().count(), report.scans - report.no_estimate);
    let metrics = std::fs::read_to_string(tmp.join("out/metrics.txt")).expect("metrics");
    assert!(
        metrics.contains("scan matching") && metrics.contains("wheel odometry"),
        "{metrics}"
    );
    let sm = report.scan_matching.expect("relations inside the slice");
    assert!(sm.short.translation.count > 10);
    let wheel = report.wheel_odometry.expect("wheel figures");
    assert!(sm.short.translation.mean < 0.05, "{metrics}");
    assert!(
        sm.short.rotation.mean < wheel.short.rotation.mean,
        "{metrics}"
    );
    std::fs::remove_dir_all(&tmp).ok();
}
