//! A commanded flipper never passes its joint limits.

use rosi_sim::{Scenario, ScenarioKind, SensorConfig, Sim, SimConfig};

/// Tolerance on the limits, rad: the multibody joint's residual under the robot's weight
/// (about 1.2e-3 rad seen at the upper limit, 4e-5 rad at the lower one).
const TOLERANCE: f64 = 2e-3;

#[test]
fn flippers_driven_into_both_limits_stop_there() {
    let config = SimConfig::new(Scenario::new(ScenarioKind::Flat))
        .with_sensors(SensorConfig::default().without_ray_sensors());
    let mut sim = Sim::new(config).expect("a valid configuration");
    let limits = sim.geometry().flipper_limits();
    let (mut lowest, mut highest) = ([f64::INFINITY; 4], [f64::NEG_INFINITY; 4]);
    // Raise at full speed well past the time the lower limit takes, then lower all the way.
    let raise = (limits.lower - sim.flipper_angles()[0]).abs() / limits.velocity + 1.0;
    let lower = (limits.upper - limits.lower) / limits.velocity + 1.0;
    for (speed, seconds) in [(-limits.velocity, raise), (limits.velocity, lower)] {
        sim.set_flipper_speeds([speed; 4])
            .expect("a feasible command");
        for _ in 0..(seconds / sim.dt()).round() as usize {
            sim.step();
            for (i, a) in sim.flipper_angles().into_iter().enumerate() {
                lowest[i] = lowest[i].min(a);
                highest[i] = highest[i].max(a);
            }
        }
    }
    println!(
        "lowest {lowest:?}, highest {highest:?}, limits [{}, {}]",
        limits.lower, limits.upper
    );
    for i in 0..4 {
        assert!(
            lowest[i] >= limits.lower - TOLERANCE,
            "module {}: {}",
            i + 1,
            lowest[i]
        );
        assert!(
            highest[i] <= limits.upper + TOLERANCE,
            "module {}: {}",
            i + 1,
            highest[i]
        );
        // The limits were really reached, so the test would see a joint passing them.
        assert!(
            lowest[i] < limits.lower + 0.05,
            "module {}: {}",
            i + 1,
            lowest[i]
        );
        assert!(
            highest[i] > limits.upper - 0.05,
            "module {}: {}",
            i + 1,
            highest[i]
        );
    }
}
