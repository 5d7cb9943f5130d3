//! Real-time factor of the simulator on 30 s of the `rail` scenario: physics and encoders only
//! (with the IMU and ground truth, which cost next to nothing), then with the VLP-16 at 10 Hz.
//!
//! `cargo run --release -p rosi-sim --bin sim-bench` (single-threaded).

use rosi_sim::{Scenario, ScenarioKind, SensorConfig, Sim, SimConfig, SimError};
use std::time::Instant;

/// Simulated duration of each run, s.
const DURATION_S: f64 = 30.0;

/// CPU time of this thread, s, from `/proc/thread-self/schedstat` (Linux), which unlike the
/// wall clock does not count the time other processes take on a loaded machine.
fn thread_cpu_time() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = stat.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// Wall and CPU time of a run, s.
struct Timing {
    wall: f64,
    cpu: Option<f64>,
}

impl Timing {
    fn report(&self, what: &str) {
        print!(
            "rail, {DURATION_S} s, {what}: {:.3} s wall (real-time factor {:.1}x)",
            self.wall,
            DURATION_S / self.wall
        );
        match self.cpu {
            Some(cpu) => println!(
                ", {cpu:.3} s on one core (real-time factor {:.1}x)",
                DURATION_S / cpu
            ),
            None => println!(),
        }
    }
}

/// Runs 30 s of the rail scenario with `sensors` under an open-loop drive (forward at 0.3 m/s,
/// the flippers lowered then raised in turn); returns the wall time, s, and the points cast.
fn run(sensors: SensorConfig) -> Result<(Timing, u64), SimError> {
    let config = SimConfig::new(Scenario::new(ScenarioKind::Rail)).with_sensors(sensors);
    let mut sim = Sim::new(config)?;
    let speed = sim.geometry().flipper_limits().velocity * 0.5;
    sim.set_body_velocity(0.3, 0.0)?;
    let steps = (DURATION_S / sim.dt()).round() as u64;
    let mut points = 0u64;
    let start = Instant::now();
    let cpu_start = thread_cpu_time();
    // The flippers go down for 2.5 s, then up for 2.5 s, and so on.
    let phase_steps = (2.5 / sim.dt()).round() as u64;
    for k in 0..steps {
        if k % phase_steps == 0 {
            let down = (k / phase_steps).is_multiple_of(2);
            sim.set_flipper_speeds([if down { speed } else { -speed }; 4])?;
        }
        let readings = sim.step();
        if readings.point_cloud {
            points += sim.point_cloud().map_or(0, |c| c.len() as u64);
        }
    }
    let timing = Timing {
        wall: start.elapsed().as_secs_f64(),
        cpu: cpu_start.zip(thread_cpu_time()).map(|(a, b)| b - a),
    };
    Ok((timing, points))
}

fn main() -> Result<(), SimError> {
    let base = SensorConfig::default().without_ray_sensors();
    let (timing, _) = run(base.clone())?;
    timing.report("physics + encoders (target 100x)");
    let with_lidar = base.with_lidar(SensorConfig::default().lidar);
    let (timing, points) = run(with_lidar)?;
    timing.report("physics + encoders + VLP-16 at 10 Hz (target 10x)");
    println!(
        "{:.0} lidar points per sweep",
        points as f64 / (DURATION_S * 10.0)
    );
    Ok(())
}
