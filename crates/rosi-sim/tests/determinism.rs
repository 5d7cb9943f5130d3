//! The same seed, scenario and commands give a bitwise-identical run; another seed changes the
//! noise but not the physics.

use rosi_sim::{Scenario, ScenarioKind, SensorConfig, Sim, SimConfig};

/// Everything observable of a run, as bits.
#[derive(Debug, PartialEq, Eq)]
struct Trace {
    poses: Vec<[u64; 7]>,
    joints: Vec<u64>,
    imu: Vec<u64>,
    cloud: Vec<u32>,
}

fn run(seed: u64) -> Trace {
    let sensors = SensorConfig::default().with_laser(None);
    let config = SimConfig::new(Scenario::new(ScenarioKind::Step))
        .with_seed(seed)
        .with_sensors(sensors);
    let mut sim = Sim::new(config).expect("a valid configuration");
    let mut trace = Trace {
        poses: Vec::new(),
        joints: Vec::new(),
        imu: Vec::new(),
        cloud: Vec::new(),
    };
    let speed = sim.geometry().flipper_limits().velocity;
    sim.set_body_velocity(0.4, 0.2).expect("a feasible command");
    sim.set_flipper_speeds([speed, -speed, 0.5 * speed, 0.0])
        .expect("a feasible command");
    for k in 0..(1.5 / sim.dt()) as usize {
        if k == 150 {
            sim.set_flipper_speeds([-speed; 4])
                .expect("a feasible command");
        }
        let readings = sim.step();
        let pose = sim.pose();
        let q = nalgebra::UnitQuaternion::from_rotation_matrix(&pose.rotation);
        let t = pose.translation;
        trace
            .poses
            .push([t.x, t.y, t.z, q.i, q.j, q.k, q.w].map(f64::to_bits));
        if readings.joint_state {
            let j = sim.joint_state();
            trace.joints.extend(
                j.flippers
                    .position
                    .iter()
                    .chain(&j.wheels.velocity)
                    .map(|v| v.to_bits()),
            );
        }
        if readings.imu {
            let imu = sim.imu();
            trace.imu.extend(
                imu.angular_velocity
                    .iter()
                    .chain(&imu.linear_acceleration)
                    .map(|v| v.to_bits()),
            );
        }
        if readings.point_cloud {
            let cloud = sim.point_cloud().expect("a lidar");
            trace.cloud.extend(cloud.points().iter().flat_map(|p| {
                p.position
                    .map(f32::to_bits)
                    .into_iter()
                    .chain([p.time_offset_ns])
            }));
        }
    }
    trace
}

#[test]
fn two_runs_with_the_same_seed_are_identical() {
    let a = run(7);
    let b = run(7);
    assert!(!a.cloud.is_empty() && !a.imu.is_empty() && !a.joints.is_empty());
    assert_eq!(a, b);
}

#[test]
fn another_seed_changes_only_the_noise() {
    let a = run(7);
    let c = run(8);
    assert_eq!(
        a.poses, c.poses,
        "the physics does not depend on the noise seed"
    );
    assert_ne!(a.imu, c.imu);
    assert_ne!(a.cloud, c.cloud);
}
