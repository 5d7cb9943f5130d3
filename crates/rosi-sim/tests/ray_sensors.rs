//! The VLP-16 and the 2D laser return the known distance to a wall within their noise.
//!
//! The robot stands in the inspection hall facing its west wall (the plane x = HALL_X_MIN);
//! every beam is intersected with that plane and the floor (z = 0), and each return that the
//! geometry says comes from the wall must match that distance.

use nalgebra::Vector3;
use rosi_kinematics::{Pose, Pose2};
use rosi_sim::{HALL_X_MIN, Scenario, ScenarioKind, SensorConfig, Sim, SimConfig};

/// The robot at rest facing the wall, after its sensors made one full reading.
fn robot_facing_the_wall() -> Sim {
    let start = Pose2::new(HALL_X_MIN + 2.0, 0.0, std::f64::consts::PI);
    let config = SimConfig::new(Scenario::new(ScenarioKind::Inspection))
        .with_start(start)
        .with_sensors(SensorConfig::default());
    let mut sim = Sim::new(config).expect("a valid configuration");
    // Settle onto the ground, then wait for a complete sweep taken at rest.
    for _ in 0..(0.5 / sim.dt()) as usize {
        sim.step();
    }
    let mut sweeps = 0;
    while sweeps < 2 {
        sweeps += usize::from(sim.step().point_cloud);
    }
    sim
}

/// Distance from `origin` along the unit `dir` to the wall and to the floor (infinite if the
/// ray points away).
fn distances(origin: &Vector3<f64>, dir: &Vector3<f64>) -> (f64, f64) {
    let wall = if dir.x < 0.0 {
        (HALL_X_MIN - origin.x) / dir.x
    } else {
        f64::INFINITY
    };
    let floor = if dir.z < 0.0 {
        -origin.z / dir.z
    } else {
        f64::INFINITY
    };
    (wall, floor)
}

/// Whether the wall is what a ray of those distances hits, clear of the floor and of the
/// wall's edges.
fn hits_wall(origin: &Vector3<f64>, dir: &Vector3<f64>, wall: f64, floor: f64) -> bool {
    let p = origin + dir * wall;
    wall < floor - 0.05 && p.y.abs() < 3.0 && p.z > 0.02 && p.z < 2.5
}

#[test]
fn lidar_points_on_the_wall_are_at_the_wall() {
    let sim = robot_facing_the_wall();
    let lidar = SensorConfig::default().lidar.expect("a lidar");
    let sensor: Pose = sim.pose().compose(&lidar.mount);
    let cloud = sim.point_cloud().expect("a lidar");
    assert!(cloud.len() > 10_000, "{} points", cloud.len());
    // Per-point times: in firing order, spread over the whole sweep.
    let period_ns = (1e9 / lidar.rate_hz) as u32;
    let times: Vec<u32> = cloud.points().iter().map(|p| p.time_offset_ns).collect();
    assert!(times.windows(2).all(|w| w[0] <= w[1]));
    assert!(times[0] < period_ns / 100 && times[times.len() - 1] > period_ns / 100 * 99);
    assert!(times.iter().all(|&t| t < period_ns));
    let mut errors = Vec::new();
    for point in cloud.points() {
        let local = Vector3::from(point.position.map(f64::from));
        let range = local.norm();
        let dir = sensor.rotation * (local / range);
        let (wall, floor) = distances(&sensor.translation, &dir);
        if hits_wall(&sensor.translation, &dir, wall, floor) {
            errors.push(range - wall);
        }
    }
    let bound = 5.0 * lidar.range_noise + 0.005;
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    let worst = errors.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    println!(
        "{} wall points, mean error {mean:.4} m, worst {worst:.4} m",
        errors.len()
    );
    assert!(errors.len() > 1000, "{} wall points", errors.len());
    assert!(worst < bound, "worst error {worst} m");
    assert!(mean.abs() < 0.003, "mean error {mean} m");
}

#[test]
fn laser_ranges_on_the_wall_are_at_the_wall() {
    let sim = robot_facing_the_wall();
    let laser = SensorConfig::default().laser.expect("a laser");
    let sensor: Pose = sim.pose().compose(&laser.mount);
    let scan = sim.laser_scan().expect("a laser");
    assert_eq!(scan.ranges().len(), laser.beams());
    let mut errors = Vec::new();
    for (i, &range) in scan.ranges().iter().enumerate() {
        let a = scan.angle(i);
        let dir = sensor.rotation * Vector3::new(a.cos(), a.sin(), 0.0);
        let (wall, floor) = distances(&sensor.translation, &dir);
        if hits_wall(&sensor.translation, &dir, wall, floor) && wall < laser.range_max - 0.1 {
            errors.push(f64::from(range) - wall);
        }
        if wall.min(floor) > laser.range_max + 0.1 {
            assert_eq!(
                range,
                f32::INFINITY,
                "beam {i} beyond the range has a return"
            );
        }
    }
    let worst = errors.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    println!("{} wall beams, worst error {worst:.4} m", errors.len());
    assert!(errors.len() > 50, "{} wall beams", errors.len());
    assert!(
        worst < 5.0 * laser.range_noise + 0.005,
        "worst error {worst} m"
    );
}
