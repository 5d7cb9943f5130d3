//! Runs the 3D odometry along the synthetic hall and prints per-revolution figures:
//! `cargo run --release -p rosi-odom --example hall [-- SPEED SCANS [no-deskew]]`.

use nalgebra::{Point3, Rotation3, Vector3};
use rosi_kinematics::Pose;
use rosi_odom::odom3d::{MeasuredMotion, Odometry3d, Odometry3dConfig};
use rosi_odom::synthetic::{Hall, Vlp16};

fn main() {
    let mut args = std::env::args().skip(1);
    let speed: f64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(0.05);
    let scans: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(40);
    let hall = Hall::new(40.0, 10.0, 4.0, 0.4, 5.0);
    let lidar = Vlp16::default();
    let start = Point3::new(1.0, 0.3, 0.445);
    let deskew = args.next().is_none_or(|a| a != "no-deskew");
    let mut odom = Odometry3d::new(Odometry3dConfig {
        deskew,
        ..Odometry3dConfig::default()
    });
    for k in 0..scans {
        let stamp = k as f64 * lidar.period;
        let at = |t: f64| {
            Pose::new(
                start.coords + Vector3::new(speed * (stamp + t), 0.0, 0.0),
                Rotation3::identity(),
            )
        };
        let points = lidar.scan(&hall, at, k as u64);
        let t0 = std::time::Instant::now();
        let r = odom.process(stamp, &points, MeasuredMotion::default());
        let ms = 1e3 * t0.elapsed().as_secs_f64();
        match r {
            Ok(e) => println!(
                "{k:3} {:.2} ms  x {:.4} (true {:.4}) y {:+.4} z {:+.4}  {:?}",
                ms,
                e.pose.translation.x,
                speed * stamp,
                e.pose.translation.y,
                e.pose.translation.z,
                e.stats
            ),
            Err(e) => println!("{k:3} {ms:.2} ms  no estimate: {e}"),
        }
    }
    println!("map points {}", odom.map().len());
}
