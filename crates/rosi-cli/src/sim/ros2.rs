//! `rosi-cli sim --ros2`: the simulated robot behind the ROS 2 interface of a robot profile,
//! so that the whole chain runs as on the real robot (thesis Fig. 5.1): controller ->
//! rosi-bus -> driver (`rosi-cli run`) -> DDS -> simulated robot.
//!
//! The sim plays the robot with a [`RobotEndpoint`]: the profile's topics, its QoS, the ROS 2
//! type names, and the raw robot conventions through the inverse of the profile's mapping.
//! Every telemetry period ([`TELEMETRY_PERIOD_S`], 40 Hz) of simulated time it publishes the
//! flipper positions, track speeds and IMU (and a new scan of the 2D laser, at its 10 Hz, as
//! the robot does, for `rosi-cli run --preset auto`), applies the latest commands that
//! arrived, and advances the physics, paced to the wall clock: the controller on the other
//! side runs free, so the sim cannot wait for it. Nothing is in lock-step, so two runs are not
//! identical.
//!
//! The sim starts its clock when the first command with a non-zero speed arrives (the
//! controller has discovered the robot and drives it; until then it publishes the initial
//! state), and gives up after [`CONTROLLER_WAIT`]. The run is evaluated at every physics step
//! with the same success criteria as the lock-step run ([`crate::sim::report`]). What the
//! ROS 2 interface does not carry is missing from the report: the sequence's timeline, its
//! faults and the controller's counters (the controller prints its own when it stops).

use crate::sim::controller::ControllerLog;
use crate::sim::nodes::{Sample, observation};
use crate::sim::report::Evaluator;
use crate::sim::run::{Prepared, RunConfig, RunError, RunOutcome, prepare};
use rosi_driver::robot::{Commands, RobotEndpoint};
use rosi_driver::{BridgeError, Profile, ProfileError};
use rosi_sim::Sim;
use std::path::Path;
use std::time::{Duration, Instant};

/// Telemetry period of the simulated robot, s of simulated time (ROSI's 40 Hz loop).
pub const TELEMETRY_PERIOD_S: f64 = 0.025;
/// How long the sim waits for a controller to drive it, wall time.
pub const CONTROLLER_WAIT: Duration = Duration::from_secs(30);
/// The ROS 2 node name of the simulated robot.
pub const NODE_NAME: &str = "rosi_sim";

/// Why the run behind ROS 2 could not be carried out.
#[derive(Debug, thiserror::Error)]
pub enum Ros2Error {
    /// The robot profile could not be used.
    #[error(transparent)]
    Profile(#[from] ProfileError),
    /// The ROS 2 side failed.
    #[error("ROS 2: {0}")]
    Ros(#[from] BridgeError),
    /// No controller sent a non-zero command in time.
    #[error(
        "no controller drove the robot within {0:?} (is `rosi-cli run` running on the same DDS domain and topics?)"
    )]
    NoController(Duration),
}

/// Publishes the state of `sim` as the robot's telemetry.
fn publish(robot: &RobotEndpoint, sim: &Sim) -> Result<(), Ros2Error> {
    robot.publish_joints(sim.joint_state())?;
    robot.publish_imu(sim.imu())?;
    Ok(())
}

fn nonzero(commands: &Commands) -> bool {
    let any = |c: Option<[f64; 4]>| c.is_some_and(|s| s.iter().any(|&u| u != 0.0));
    any(commands.flipper) || any(commands.traction)
}

/// Carries out the run `config` with the simulated robot behind the ROS 2 interface of the
/// profile at `profile` (the shipped ROSI profile if `None`); `progress` gets the simulated
/// time after each telemetry period.
pub fn run(
    config: &RunConfig,
    profile: Option<&Path>,
    progress: &mut dyn FnMut(f64),
) -> Result<RunOutcome, RunError> {
    let profile = match profile {
        Some(path) => Profile::load(path),
        None => Profile::rosi(),
    }
    .map_err(Ros2Error::from)?;
    let Prepared {
        mut sim,
        scenario,
        goal,
        setup,
        ..
    } = prepare(config, true)?;
    let mut robot = RobotEndpoint::start(&profile, NODE_NAME).map_err(Ros2Error::from)?;
    let steps = ((TELEMETRY_PERIOD_S / sim.dt()).round() as u32).max(1);
    let period = Duration::from_nanos(sim.dt_ns() * u64::from(steps));

    // Discovery: the initial state until a controller drives.
    let waiting = Instant::now();
    let mut commands = loop {
        publish(&robot, &sim)?;
        let commands = robot.take_commands();
        if nonzero(&commands) {
            break commands;
        }
        if waiting.elapsed() > CONTROLLER_WAIT {
            return Err(Ros2Error::NoController(CONTROLLER_WAIT).into());
        }
        robot.wait(period).map_err(Ros2Error::from)?;
    };
    log::info!(
        "a controller drives the robot after {:.1} s",
        waiting.elapsed().as_secs_f64()
    );

    let mut evaluator = Evaluator::new(goal);
    let mut samples = Vec::new();
    let mut flipper = [0.0; 4];
    let mut next = Instant::now();
    while !evaluator.done() {
        if let Some(speed) = commands.flipper {
            sim.set_flipper_speeds(speed)?;
            evaluator.observe_command(&speed);
            flipper = speed;
        }
        if let Some(speed) = commands.traction {
            sim.set_wheel_speeds(speed)?;
        }
        let pose = sim.pose();
        samples.push(Sample {
            t: sim.time_ns() as f64 * 1e-9,
            state: None,
            reference: f64::NAN,
            output: f64::NAN,
            predicted: f64::NAN,
            command: flipper,
            position: pose.translation.into(),
            pitch: pose.rpy().y,
            flippers: sim.flipper_angles(),
            wheels_on_ground: sim.wheels_on_ground(),
        });
        let mut scanned = false;
        for _ in 0..steps {
            scanned |= sim.step().laser_scan;
            evaluator.observe(&observation(&sim));
        }
        if let (true, Some(scan)) = (scanned, sim.laser_scan()) {
            robot.publish_scan(scan).map_err(Ros2Error::from)?;
        }
        progress(sim.time_ns() as f64 * 1e-9);
        next += period;
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
        publish(&robot, &sim)?;
        commands = robot.take_commands();
    }
    Ok(RunOutcome {
        report: evaluator.report(setup, &ControllerLog::default()),
        samples,
        scenario,
    })
}
