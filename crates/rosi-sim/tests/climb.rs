//! A scripted open-loop flipper and traction sequence climbs the 0.14 m step and crosses the
//! 0.18 m rail, on the flipper tracks.

use rosi_sim::{RAIL_BASE_WIDTH, Scenario, ScenarioKind, SensorConfig, Sim, SimConfig};

/// One phase of an open-loop script: for `seconds`, drive at `v` (m/s) with the front and rear
/// flippers at the given fractions of their speed limit (positive lowers the tips).
struct Phase {
    seconds: f64,
    v: f64,
    front: f64,
    rear: f64,
}

const fn phase(seconds: f64, v: f64, front: f64, rear: f64) -> Phase {
    Phase {
        seconds,
        v,
        front,
        rear,
    }
}

/// What a run did.
#[derive(Debug)]
struct Outcome {
    /// Final base_link position, m.
    x: f64,
    z: f64,
    /// Final roll and pitch, rad.
    roll: f64,
    pitch: f64,
    /// base_link height at rest on the flat ground, after the first phase, m.
    rest_z: f64,
    /// Distance from base_link to the farthest rear point of the robot (rear flipper tip), m.
    rear_reach: f64,
    /// Smallest chassis-obstacle clearance seen, m.
    min_clearance: f64,
}

fn run(scenario: Scenario, script: &[Phase]) -> Outcome {
    let config =
        SimConfig::new(scenario).with_sensors(SensorConfig::default().without_ray_sensors());
    let mut sim = Sim::new(config).expect("a valid configuration");
    let max = sim.geometry().flipper_limits().velocity;
    let mut min_clearance = f64::INFINITY;
    let mut rest_z = None;
    for p in script {
        sim.set_body_velocity(p.v, 0.0).expect("a feasible command");
        let (f, r) = (p.front * max, p.rear * max);
        // Module order: front-right, rear-right, front-left, rear-left.
        sim.set_flipper_speeds([f, r, f, r])
            .expect("a feasible command");
        for _ in 0..(p.seconds / sim.dt()).round() as usize {
            sim.step();
            min_clearance = min_clearance.min(sim.chassis_clearance());
        }
        let t = sim.pose().translation;
        rest_z.get_or_insert(t.z);
        let rpy = sim.pose().rpy();
        let a = sim.flipper_angles().map(f64::to_degrees);
        println!(
            "t {:5.2} x {:.3} z {:.3} pitch {:6.1} flippers f {:6.1} r {:6.1} clearance {:.3}",
            sim.time_ns() as f64 * 1e-9,
            t.x,
            t.z,
            rpy.y.to_degrees(),
            a[0],
            a[1],
            sim.chassis_clearance()
        );
    }
    let rpy = sim.pose().rpy();
    let t = sim.pose().translation;
    Outcome {
        x: t.x,
        z: t.z,
        roll: rpy.x,
        pitch: rpy.y,
        rest_z: rest_z.unwrap_or(f64::NAN),
        rear_reach: -sim.geometry().modules[1].pivot.x + sim.geometry().flipper_length,
        min_clearance,
    }
}

#[test]
fn the_scripted_sequence_climbs_the_step() {
    let step = Scenario::new(ScenarioKind::Step);
    let script = [
        phase(1.0, 0.0, -1.0, 1.0),
        phase(3.0, 0.3, 0.0, 0.0),
        phase(1.5, 0.3, 1.0, 1.0),
        phase(1.0, 0.3, 0.0, 0.0),
        phase(1.0, 0.3, 0.0, 0.0),
        phase(1.0, 0.3, 0.0, 0.0),
        phase(1.5, 0.3, -0.5, -1.0),
        phase(1.0, 0.3, 0.0, 0.0),
        phase(1.0, 0.3, 0.0, 0.0),
    ];
    let out = run(step, &script);
    println!("{out:?}");
    // On top of the plateau: raised by the step height, level, the rear flipper tips past the
    // step's face.
    let h = step.obstacle_height;
    assert!((out.z - out.rest_z - h).abs() < 0.02, "{out:?}");
    assert!(out.x - out.rear_reach > step.obstacle_distance, "{out:?}");
    assert!(out.roll.abs() < 0.05 && out.pitch.abs() < 0.05, "{out:?}");
    // On the flipper tracks: the chassis never touched the step.
    assert!(out.min_clearance > 0.0, "{out:?}");
}

#[test]
fn the_scripted_sequence_crosses_the_rail() {
    let rail = Scenario::new(ScenarioKind::Rail);
    let script = [
        phase(1.0, 0.0, -1.0, 1.0),
        phase(3.0, 0.3, 0.0, 0.0),
        phase(1.5, 0.05, 1.0, 1.0),
        phase(1.5, 0.05, 1.0, 0.0),
        phase(1.0, 0.3, 0.0, 0.0),
        phase(1.0, 0.3, 0.0, 0.0),
        phase(1.0, 0.3, 0.0, 0.0),
        phase(1.0, 0.3, 0.0, 0.0),
        phase(1.0, 0.3, 0.0, 0.0),
        phase(1.5, 0.3, -1.0, -1.0),
        phase(1.0, 0.3, 0.0, 0.0),
    ];
    let out = run(rail, &script);
    println!("{out:?}");
    // Back on the ground beyond the rail, level, the rear flipper tips past the rail's foot.
    assert!((out.z - out.rest_z).abs() < 0.02, "{out:?}");
    assert!(
        out.x - out.rear_reach > rail.obstacle_distance + RAIL_BASE_WIDTH / 2.0,
        "{out:?}"
    );
    assert!(out.roll.abs() < 0.05 && out.pitch.abs() < 0.05, "{out:?}");
    // The body was carried over on the flippers: the chassis never touched the rail.
    assert!(out.min_clearance > 0.0, "{out:?}");
}
