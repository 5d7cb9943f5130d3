//! The relations metric on the real `aces` log (Radish), scan matching alone and with the
//! wheel-odometry prior, beside the wheel odometry itself.

use std::path::PathBuf;

use rosi_odom::clf::{ClfLog, read_clf};
use rosi_odom::noise_split::three_cornered_hat;
use rosi_odom::odom2d::{MotionPrior2, Odometry2dConfig};
use rosi_odom::relations::read_relations;
use rosi_odom::run2d::{
    ClfOdometryOptions, LASER_LATENCY_S, PriorSource, RelationsSummary, SHORT_RELATION_S,
    STAMP_OUT_OF_ORDER, calibrate_laser_offset, odometry_from_log, relations_started_later,
    run_clf_odometry, synchronised_wheel_odometry,
};

/// The Radish logs in `../shared/data/radish`, or `None` (the test skips) where they are
/// absent; under `ROSI_REQUIRE_DATA=1` (set by `.ci/run`) their absence fails the test.
fn radish() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/radish");
    if dir.join("aces.clf.bz2").exists() {
        return Some(dir);
    }
    let required = std::env::var("ROSI_REQUIRE_DATA").as_deref() == Ok("1");
    assert!(
        !required,
        "data required (ROSI_REQUIRE_DATA=1) but {} is absent",
        dir.display()
    );
    eprintln!("skipped: {} is absent", dir.display());
    None
}

/// Scan matching with the wheel-odometry prior, no loop closure, against the targets
/// (release and dev profiles give the same numbers). The prior is the odometry at each scan's
/// acquisition time, moved to the laser by the offset calibrated from the log itself.
///
/// Met: short relations 0.30 deg (target 0.5 deg; wheel odometry 0.86 deg); all relations
/// 0.125 m and 0.62 deg (targets 0.17 m, 1.2 deg; wheel odometry 0.549 m, 2.33 deg), and below
/// 0.17 m in each of the four runs started a scan apart, asserted below (0.119-0.139 m; with 4
/// keyframes instead of 8 the figure was chance, 0.15-0.33 m).
/// Not met: short relations, translation 0.0330 m against 0.03 m (wheel odometry 0.0373 m;
/// 0.0330-0.0333 m in the four starts), asserted at the figure reached.
///
/// The logged wheel odometry is the latest `ODOM` record at each scan's stamp, 0.12 s stale on
/// average; interpolated at the scans' acquisition times (`synchronised_wheel_odometry`) it
/// reaches 0.0321 m and 0.446 deg on the short relations by itself. 475 of the 1168 short
/// ground-truth relations equal the stale odometry to 2 mm, and almost all the rest differ
/// from it by steps of a 5 cm grid (0.05, 0.071, 0.1, 0.112, 0.15 m): if the ground truth
/// rounds to that grid, exact relative poses would score about 0.019 m (the mean distance of a
/// uniform point to the nearest node of a 5 cm grid). 49 short relations are off by more than
/// 7 cm where scan matching and both wheel odometries agree within 3 cm; they alone add 4.2 mm.
/// The ground truth's own spread along the heading is 0.039 m (three-cornered hat, asserted in
/// the test of scan matching alone), which alone would score about 0.031 m.
///
/// `cargo run --release -p rosi-odom --example aces` prints every figure.
#[test]
fn aces_scan_matching_against_the_targets() {
    let Some(dir) = radish() else { return };
    let log = read_clf(&dir.join("aces.clf.bz2")).expect("aces log");
    assert_eq!(log.scans.len(), 7374);
    let relations = read_relations(&dir.join("aces.relations")).expect("relations");
    let mut config = Odometry2dConfig {
        prior: MotionPrior2::WheelOdometry,
        ..Odometry2dConfig::default()
    };
    let offset = calibrate_laser_offset(&log, &config).expect("turns enough to calibrate");
    // About 6 cm ahead of the turning centre; `robot_frontlaser_offset` in the log says 0.
    assert!(
        (0.03..0.09).contains(&offset.x) && offset.y.abs() < 0.02,
        "{offset}"
    );
    config.laser_offset = offset;
    let run = odometry_from_log(&log, &config);
    let ours = RelationsSummary::evaluate(&run.scan_matching, &relations);
    let wheel = RelationsSummary::evaluate(&run.wheel_odometry, &relations);
    let synced = RelationsSummary::evaluate(
        &synchronised_wheel_odometry(&log, LASER_LATENCY_S),
        &relations,
    );
    let mut text = String::new();
    ours.write(&mut text, "scan matching").expect("format");
    wheel.write(&mut text, "wheel odometry").expect("format");
    synced.write(&mut text, "wheel, synced").expect("format");
    println!(
        "{} of {} scans without estimate {:?}\n{text}",
        run.no_estimate, run.scans, run.no_estimate_reasons
    );
    let (short, all) = (&ours.short, &ours.all);
    assert_eq!((short.skipped, all.skipped), (0, 0));
    assert_eq!(short.translation.count, 1168);
    assert_eq!(all.translation.count, 1279);
    assert!(
        run.no_estimate < 20,
        "{} scans without estimate",
        run.no_estimate
    );
    // The targets, but the short translation (see above).
    assert!(short.rotation.mean.to_degrees() < 0.5, "{text}");
    assert!(all.rotation.mean.to_degrees() < 1.2, "{text}");
    let later = (1..4).map(|skip| relations_started_later(&log, &config, &relations, skip));
    for (skip, r) in std::iter::once(ours).chain(later).enumerate() {
        assert!(r.short.translation.mean < 0.034, "start {skip}: {r:?}");
        assert!(r.all.translation.mean < 0.17, "start {skip}: {r:?}");
    }
    // The synchronised wheel odometry's figures quoted above (0.0321 m, 0.446 deg).
    assert!(synced.short.translation.mean < 0.033, "{text}");
    assert!(synced.short.rotation.mean.to_degrees() < 0.45, "{text}");
    // Better than the logged wheel odometry everywhere.
    for (a, b) in [(short, &wheel.short), (all, &wheel.all)] {
        assert!(a.translation.mean < b.translation.mean, "{text}");
        assert!(a.rotation.mean < b.rotation.mean, "{text}");
    }
}

/// Scan matching alone (no wheel odometry: each scan placed by the correlative search around
/// the constant-velocity prediction, then ICP), in four runs started a scan apart.
///
/// Met in each: short relations 0.29-0.31 deg (target 0.5 deg), all relations 0.59-0.65 deg
/// (target 1.2 deg). Not met: short relations 0.035-0.036 m (target 0.03 m; the wheel prior's
/// 0.033 m is near the ground truth's own inconsistency, see above); all relations 0.143,
/// 0.150, 0.132 and 0.171 m (target 0.17 m), asserted at the figures reached (over twelve
/// starts 0.122-0.199 m, mean 0.147 m, two above 0.17 m; with the search's headings every
/// degree instead of every quarter degree, 0.127-0.363 m, mean 0.186 m, seven above: a
/// corridor at 1084-1091 s where the search landed up to 0.11 m off along the corridor and
/// ICP slid on from there, see `Odometry2dConfig::laser_only_window`). The same corridor made
/// start 0 0.269 m when the scan points were mapped with nalgebra's rounding instead of
/// `se2::transform`'s, a last-bit change: the estimate slid about 3 m back along it in 7 s.
/// Tighter constant-velocity priors along the heading (0.02-0.1 m instead of 0.2 m) did not
/// steady it: the four starts' mean went from 0.149 m to 0.146-0.200 m. Nor did ICP's prior
/// centred on the prediction, or the direction along the corridor put back to the prediction
/// where the scan fixes it by less than a few points' worth (rosi-odom's README, 2026-12-24).
///
/// Where the match from the correlative search fails (too few correspondences: the robot
/// faces clutter at 1 m at 579.9 s; a 3 s gap in which it turns 80 degrees at 610-613 s), the
/// heading search keeps the match likeliest on the correlative grid, and only if likelier than
/// the search's own pose. Keeping the match with the most correspondences instead took a false
/// minimum 52 degrees off at 579.9 s in one start: 0.14-1.28 m over the four starts.
#[test]
fn aces_scan_matching_alone_against_the_targets() {
    let Some(dir) = radish() else { return };
    let log = read_clf(&dir.join("aces.clf.bz2")).expect("aces log");
    let relations = read_relations(&dir.join("aces.relations")).expect("relations");
    let config = Odometry2dConfig {
        prior: MotionPrior2::ConstantVelocity,
        ..Odometry2dConfig::default()
    };
    let run = odometry_from_log(&log, &config);
    let first = RelationsSummary::evaluate(&run.scan_matching, &relations);
    let later = (1..4).map(|skip| relations_started_later(&log, &config, &relations, skip));
    for (skip, r) in std::iter::once(first).chain(later).enumerate() {
        let mut text = String::new();
        r.write(&mut text, "scan matching").expect("format");
        println!("start {skip}:\n{text}");
        assert!(
            r.short.rotation.mean.to_degrees() < 0.5,
            "start {skip}: {text}"
        );
        assert!(
            r.all.rotation.mean.to_degrees() < 1.2,
            "start {skip}: {text}"
        );
        assert!(r.short.translation.mean < 0.037, "start {skip}: {text}");
        assert!(r.all.translation.mean < 0.18, "start {skip}: {text}");
    }
    // The short relations' disagreement split among the ground truth, scan matching alone and
    // the wheel odometry (logged, and synchronised with the scans), all three independent but
    // for the ground truth's mapper having used the same scans, which shrinks its share. The
    // ground truth's own spread along the heading is 0.038-0.039 m with either wheel odometry,
    // larger than the scan matching's in every component (0.020-0.022 m, 0.010 m, 0.16-0.22
    // deg): with that spread alone, exact relative poses would score about 0.031-0.036 m on
    // the short relations (0.036 m were its errors normal; the scores' own ratio of mean to
    // normal spread gives 0.031 m), over the target of 0.03 m.
    let synced = synchronised_wheel_odometry(&log, LASER_LATENCY_S);
    for wheels in [&run.wheel_odometry, &synced] {
        let split = three_cornered_hat(&run.scan_matching, wheels, &relations, SHORT_RELATION_S)
            .expect("short relations");
        println!("{split:?}");
        assert_eq!(split.count, 1168);
        let along = split.truth.along.expect("resolved");
        assert!(along > 0.035, "{split:?}");
        let (truth, ours) = (split.truth, split.first);
        for (t, o) in [
            (truth.along, ours.along),
            (truth.across, ours.across),
            (truth.heading, ours.heading),
        ] {
            assert!(o.expect("resolved") < t.expect("resolved"), "{split:?}");
        }
    }
}

/// Gauss-Newton on nearest-point correspondences can cycle between two sets of them; the
/// matcher stops cycling and keeps its cheapest iterate, so in no match of the first 1000 scans
/// of `aces` is the pose the iterate at the iteration limit (`Match2::iterations` is the
/// iteration of the pose; before, 16 % of the log's matches ended at the limit). One of those
/// 999 matches does run all 40 iterations, its cheapest iterate earlier.
#[test]
fn matches_stop_before_the_iteration_limit() {
    let Some(dir) = radish() else { return };
    let log = read_clf(&dir.join("aces.clf.bz2")).expect("aces log");
    // The first 1000 scans, with all the odometry records (the priors are unchanged).
    let first = ClfLog {
        scans: log.scans[..1000].to_vec(),
        ..log
    };
    let config = Odometry2dConfig::default();
    let run = odometry_from_log(&first, &config);
    assert!(run.synchronised_prior);
    assert!(run.matches.len() > 990, "{} matches", run.matches.len());
    let limit = config.icp.max_iterations;
    let at_limit = run.matches.iter().filter(|m| m.iterations >= limit).count();
    assert_eq!(
        at_limit,
        0,
        "{at_limit} of {} at the limit",
        run.matches.len()
    );
}

/// `intel` (no ground truth) steps its `ODOM` stamps back by about 0.26 s once a second, so
/// the prior is the odometry logged with the scans; interpolating those records instead (at the
/// 0.1 s latency, with 4 or 8 keyframes) made 125-134 jumps over 0.3 m between consecutive
/// poses and ended 38-47 m from the start. The robot ends its tour where it began: scan matching
/// ends 0.29 m from the start (0.33 m before the late-stamped scans were set aside alone; with
/// 4 keyframes, the earlier default, 0.9 m); the logged wheel odometry ends 62 m away.
#[test]
fn intel_runs_on_the_logged_odometry() {
    let Some(dir) = radish() else { return };
    let log = read_clf(&dir.join("intel.clf.bz2")).expect("intel log");
    assert!(!log.odometry_in_time_order());
    let run = odometry_from_log(&log, &Odometry2dConfig::default());
    assert!(!run.synchronised_prior);
    let poses = run.scan_matching.poses();
    let jumps = poses
        .windows(2)
        .filter(|w| (w[1].pose.translation - w[0].pose.translation).norm() > 0.3)
        .count();
    // 5 now; 23 when every scan stamped before a late-stamped one was refused ("time not
    // increasing", 1612 scans), each jump across such a gap.
    assert!(jumps < 10, "{jumps} jumps");
    // Only the fewest scans that leave the stamps increasing are set aside (787), and every
    // other scan is registered.
    assert_eq!(
        run.no_estimate_reasons.keys().copied().collect::<Vec<_>>(),
        [STAMP_OUT_OF_ORDER]
    );
    assert!(run.no_estimate < 800, "{:?}", run.no_estimate_reasons);
    let end = poses.last().expect("poses").pose.translation;
    assert!(end.norm() < 2.0, "ends {end} from the start");
}

/// `intel` on scan matching alone (constant-velocity prior, each scan placed by the correlative
/// search): the path is 517 m, within 10 % of the logged wheel odometry's 508 m (scan matching
/// with the wheels: 514 m, ending 0.29 m from its start), no match is rejected as implausible,
/// and the end is 0.41 m from the start (0.22 m with the window's headings every degree, not
/// every quarter degree). Without the search of every pose within reach after
/// a gap over 0.5 s (`laser_only_gap`; the log has 1409) the end was 26.4 m from the start,
/// with headings alone 7.2 m; with the velocity of each scan's last increment
/// (`velocity_baseline` 0, the stamps' errors in every velocity) the path was 1301 m, 297
/// matches were rejected and the end was 61 m away.
#[test]
fn intel_runs_on_scan_matching_alone() {
    let Some(dir) = radish() else { return };
    let log = read_clf(&dir.join("intel.clf.bz2")).expect("intel log");
    let config = Odometry2dConfig {
        prior: MotionPrior2::ConstantVelocity,
        ..Odometry2dConfig::default()
    };
    let run = odometry_from_log(&log, &config);
    let (path, wheels) = (
        run.scan_matching.path_length(),
        run.wheel_odometry.path_length(),
    );
    assert!(
        (path / wheels - 1.0).abs() < 0.1,
        "{path} m against the wheels' {wheels} m"
    );
    let implausible = run.no_estimate_reasons.get("implausible motion");
    assert!(
        implausible.is_none_or(|&n| n < 20),
        "{:?}",
        run.no_estimate_reasons
    );
    let poses = run.scan_matching.poses();
    let start = poses.first().expect("poses").pose.translation;
    let end = poses.last().expect("poses").pose.translation;
    assert!(
        (end - start).norm() < 1.0,
        "ends {} m from the start",
        (end - start).norm()
    );
}

/// The first `lines` lines of the `aces` log in `dir`, as text.
fn aces_slice(dir: &std::path::Path, lines: usize) -> String {
    use std::io::Read;
    let mut s = String::new();
    bzip2::read::MultiBzDecoder::new(std::fs::File::open(dir.join("aces.clf.bz2")).expect("open"))
        .read_to_string(&mut s)
        .expect("decompress");
    s.lines().take(lines).collect::<Vec<_>>().join("\n")
}

#[test]
fn run_writes_trajectories_and_metrics() {
    let Some(dir) = radish() else { return };
    // A short slice of the log keeps this test quick.
    let text = aces_slice(&dir, 600);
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
        metrics.contains("scan matching")
            && metrics.contains("wheel odometry")
            && metrics.contains("ground truth    triangles n=28"),
        "{metrics}"
    );
    // The ground truth's inconsistency is that of the whole relations file (28 triangles).
    let scores = report.scores.expect("relations given");
    let triangles = scores.ground_truth_triangles;
    assert_eq!(triangles.translation.count, 28);
    assert!(triangles.translation.mean > 0.03, "{triangles:?}");
    let sm = scores.scan_matching;
    assert!(sm.short.translation.count > 10);
    let wheel = scores.wheel_odometry;
    assert!(sm.short.translation.mean < 0.05, "{metrics}");
    assert!(
        sm.short.rotation.mean < wheel.short.rotation.mean,
        "{metrics}"
    );
    // The noise split needs scan matching independent of the wheels: none with their prior,
    // one over the same short relations without it.
    assert_eq!(scores.noise_split, None);
    assert!(metrics.contains("noise split    none"), "{metrics}");
    let mut alone = options.clone();
    alone.config.prior = MotionPrior2::ConstantVelocity;
    let report = run_clf_odometry(&input, &tmp.join("alone"), &alone).expect("run");
    let scores = report.scores.expect("relations given");
    let split = scores.noise_split.expect("scan matching alone");
    assert_eq!(split.count, scores.scan_matching.short.translation.count);
    let metrics = std::fs::read_to_string(tmp.join("alone/metrics.txt")).expect("metrics");
    let header = format!(
        "noise split    <= 5 s n={} (three-cornered hat",
        split.count
    );
    assert!(metrics.contains(&header), "{metrics}");
    std::fs::remove_dir_all(&tmp).ok();
}

/// A log without wheel odometry (a slice of `aces` with its `ODOM` records taken out and the
/// scans' logged poses zeroed, as a laser-only logger writes them) runs on scan matching alone:
/// the wheel-odometry prior would say at every scan that the robot stood still.
#[test]
fn a_log_without_wheel_odometry_runs_on_scan_matching_alone() {
    let Some(dir) = radish() else { return };
    let text = aces_slice(&dir, 3000);
    let laser_only: Vec<String> = text
        .lines()
        .filter(|line| !line.starts_with("ODOM"))
        .map(|line| {
            let mut fields: Vec<&str> = line.split_whitespace().collect();
            if fields.first() == Some(&"FLASER") {
                let beams: usize = fields[1].parse().expect("beam count");
                for f in &mut fields[2 + beams..8 + beams] {
                    *f = "0.0";
                }
            }
            fields.join(" ")
        })
        .collect();
    let tmp = std::env::temp_dir().join(format!("rosi-odom-laser-only-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).expect("tmp");
    let (with_wheels, without) = (tmp.join("wheels.clf"), tmp.join("laser-only.clf"));
    std::fs::write(&with_wheels, &text).expect("write");
    std::fs::write(&without, laser_only.join("\n")).expect("write");
    let options = ClfOdometryOptions::default();
    let run = |input: &PathBuf, out| run_clf_odometry(input, &tmp.join(out), &options);
    let wheels = run(&with_wheels, "wheels").expect("run");
    let alone = run(&without, "alone").expect("run");
    assert_eq!(wheels.prior_source, PriorSource::AcquisitionTimes);
    assert_eq!(alone.prior, MotionPrior2::ConstantVelocity);
    assert_eq!(alone.prior_source, PriorSource::NoWheelOdometry);
    let metrics = std::fs::read_to_string(tmp.join("alone/metrics.txt")).expect("metrics");
    assert!(
        metrics.contains("the log has no wheel odometry"),
        "{metrics}"
    );
    // What the wheel prior of a laser-only log would have done.
    let log = read_clf(&without).expect("read");
    assert!(!log.has_wheel_odometry());
    let held = odometry_from_log(&log, &Odometry2dConfig::default());
    let end = |path: &PathBuf| {
        let tum = std::fs::read_to_string(path).expect("tum");
        let last: Vec<f64> = tum
            .lines()
            .last()
            .expect("poses")
            .split_whitespace()
            .map(|v| v.parse().expect("number"))
            .collect();
        nalgebra::Vector2::new(last[1], last[2])
    };
    let reference = end(&wheels.trajectory);
    let alone_off = (end(&alone.trajectory) - reference).norm();
    let held_end = held
        .scan_matching
        .poses()
        .last()
        .expect("poses")
        .pose
        .translation;
    let held_off = (nalgebra::Vector2::new(held_end.x, held_end.y) - reference).norm();
    eprintln!(
        "path {:.2} m with the wheels, {:.2} m alone, {:.2} m held; ends {alone_off:.2} m and \
         {held_off:.2} m from the wheels' run",
        wheels.path_length,
        alone.path_length,
        held.scan_matching.path_length()
    );
    // Held to no motion the path is 24 m of the wheels' 53 m and ends 35 m from theirs; scan
    // matching alone travels 58 m and ends 0.13 m away (0.21 m with the velocity of each scan's
    // last increment, 4.3 m before each laser-only scan was placed by the correlative search:
    // 1 m, 2 % of the path, tells the two apart).
    let held_path = held.scan_matching.path_length();
    assert!(held_path < 0.6 * wheels.path_length, "{held_path}");
    assert!(
        (alone.path_length / wheels.path_length - 1.0).abs() < 0.2,
        "{}",
        alone.path_length
    );
    assert!(alone_off < 1.0 && held_off > 10.0, "{alone_off} {held_off}");
    std::fs::remove_dir_all(&tmp).ok();
}

/// The `aces` log with each `FLASER` line written as the `ROBOTLASER1` line of the same scan
/// (its beams from -90 deg every degree, the laser at the robot's pose) reads to the same
/// scans, bit for bit: the two formats feed the odometry alike.
#[test]
fn aces_as_robotlaser1_reads_to_the_same_scans() {
    let Some(dir) = radish() else {
        return;
    };
    let log = read_clf(&dir.join("aces.clf.bz2")).unwrap();
    let lines: String = log
        .scans
        .iter()
        .map(|s| {
            let ranges: Vec<String> = s.ranges.iter().map(f64::to_string).collect();
            let (x, y, theta) = (s.odom.x, s.odom.y, s.odom.yaw);
            format!(
                "ROBOTLASER1 0 {} {} {} 50.0 0.01 0 {} {} 0 {x} {y} {theta} {x} {y} {theta} \
                 0 0 0 0 0 {} nohost 0\n",
                s.angle_min,
                s.angle_increment * (s.ranges.len() - 1) as f64,
                s.angle_increment,
                s.ranges.len(),
                ranges.join(" "),
                s.time
            )
        })
        .collect();
    let again = rosi_odom::clf::parse_clf(lines.as_bytes()).unwrap();
    assert_eq!(again.scans.len(), 7374);
    assert_eq!(again.scans, log.scans);
}
