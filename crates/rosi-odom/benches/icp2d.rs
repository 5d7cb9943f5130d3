//! 2D scan matching per scan on the first 1000 scans of the real `aces` log (scan-to-local-map
//! point-to-line ICP with the default wheel-odometry prior at the scans' acquisition times,
//! keyframe map updates included), and the same without the wheels (constant-velocity prior,
//! each scan placed by the correlative search first).
//! Skips without the data.

use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use rosi_kinematics::Pose2;
use rosi_odom::clf::read_clf;
use rosi_odom::odom2d::{MotionPrior2, Odometry2d, Odometry2dConfig};
use rosi_odom::run2d::{LASER_LATENCY_S, acquisition_odometry};

fn bench(c: &mut Criterion) {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/radish/aces.clf.bz2");
    let Ok(log) = read_clf(&path) else {
        eprintln!("skipped: {} is absent", path.display());
        return;
    };
    let config = Odometry2dConfig {
        max_range: log.max_range().min(Odometry2dConfig::default().max_range),
        ..Odometry2dConfig::default()
    };
    let scans = &log.scans[..log.scans.len().min(1000)];
    let (odometry, _) = acquisition_odometry(&log, LASER_LATENCY_S);
    let wheels: Vec<Option<Pose2>> = odometry.iter().copied().map(Some).collect();
    let laser_only = vec![None; scans.len()];
    for (name, prior, odometry) in [
        ("odom2d_scan_aces", MotionPrior2::WheelOdometry, &wheels),
        (
            "odom2d_scan_aces_laser_only",
            MotionPrior2::ConstantVelocity,
            &laser_only,
        ),
    ] {
        let config = Odometry2dConfig {
            prior,
            ..config.clone()
        };
        let mut odom = Odometry2d::new(config.clone());
        let mut k = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                if k % scans.len() == 0 {
                    odom = Odometry2d::new(config.clone());
                }
                let (s, o) = (&scans[k % scans.len()], odometry[k % scans.len()]);
                k += 1;
                odom.process(s.time, &s.ranges, s.angle_min, s.angle_increment, o)
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
