//! 3D odometry per VLP-16 revolution (about 28,800 points) in the synthetic hall: the whole
//! `Odometry3d::process` (filtering, deskew, downsampling, registration, map update) on one
//! core, against a local map built from the preceding revolutions.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use nalgebra::{Point3, Rotation3, Vector3};
use rosi_kinematics::Pose;
use rosi_odom::odom3d::{MeasuredMotion, Odometry3d, Odometry3dConfig};
use rosi_odom::synthetic::{Hall, Vlp16};

fn bench(c: &mut Criterion) {
    let hall = Hall::new(40.0, 10.0, 4.0, 0.4, 5.0);
    let lidar = Vlp16::default();
    let speed = 0.3;
    let start = Point3::new(1.0, 0.3, 0.66);
    let scan = |k: usize| {
        let stamp = k as f64 * lidar.period;
        let at = |t: f64| {
            Pose::new(
                start.coords + Vector3::new(speed * (stamp + t), 0.0, 0.0),
                Rotation3::identity(),
            )
        };
        (stamp, lidar.scan(&hall, at, k as u64))
    };
    let mut odom = Odometry3d::new(Odometry3dConfig::default());
    for k in 0..10 {
        let (stamp, points) = scan(k);
        odom.process(stamp, &points, MeasuredMotion::default())
            .expect("warm-up scan");
    }
    let (stamp, points) = scan(10);
    println!("points per revolution: {}", points.len());
    c.bench_function("odom3d_revolution_hall", |b| {
        b.iter_batched(
            || odom.clone(),
            |mut o| o.process(stamp, &points, MeasuredMotion::default()),
            BatchSize::LargeInput,
        )
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
