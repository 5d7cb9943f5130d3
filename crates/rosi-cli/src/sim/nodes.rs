//! The sim node: the simulator as the owner of the lock-step clock on the bus. Before each
//! tick it publishes the joints, the IMU, the ground truth, a VLP-16 sweep completed since the
//! last tick and, with the 2D laser on, a scan taken since the last tick.

use crate::sim::report::{Evaluator, Observation};
use rosi_bus::{
    Bus, BusError, ClockOwner, ControllerStatus, FlipperCommand, GroundTruth, Imu, JointState,
    LaserScan, NegotiationState, TractionCommand,
};
use rosi_sim::{Sim, SimError};
use std::time::Duration;

/// One control period as recorded by the sim node (for the plots).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Simulated time, s.
    pub t: f64,
    /// The controller's negotiation state.
    pub state: Option<NegotiationState>,
    /// Lift reference, measured lift and model lift, m (NaN where undefined).
    pub reference: f64,
    /// Measured lift, m.
    pub output: f64,
    /// Lift of the controller's model, m.
    pub predicted: f64,
    /// Flipper speed commands, rad/s, module order.
    pub command: [f64; 4],
    /// Chassis centre, world, m.
    pub position: [f64; 3],
    /// Chassis pitch, rad (REP 103).
    pub pitch: f64,
    /// True flipper angles, rad (rosi-kinematics convention), module order.
    pub flippers: [f64; 4],
    /// Which wheels pressed on the ground or an obstacle in the last physics step.
    pub wheels_on_ground: [bool; 4],
}

/// Why the sim node stopped.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The bus failed (a peer died, timed out, or a port could not be opened).
    #[error("bus: {0}")]
    Bus(#[from] BusError),
    /// The simulator refused a command.
    #[error("simulator: {0}")]
    Sim(#[from] SimError),
}

/// Runs `sim` as the clock owner on `bus`, one tick per control period of `steps_per_tick`
/// physics steps, applying the controller's commands, until `evaluator` says the run is over.
/// `progress` gets the simulated time after each tick. Every tick waits for the lock-step
/// `participants` (the controller, a recorder, ...). Returns the recorded samples.
pub fn run_sim_node(
    bus: &Bus,
    sim: &mut Sim,
    steps_per_tick: u32,
    evaluator: &mut Evaluator,
    participants: &[&str],
    timeout: Duration,
    progress: &mut dyn FnMut(f64),
) -> Result<Vec<Sample>, NodeError> {
    let mut joints_out = bus.publisher::<JointState>()?;
    let mut imu_out = bus.publisher::<Imu>()?;
    let mut truth_out = bus.publisher::<GroundTruth>()?;
    let mut clouds_out = crate::sim::odometry::CloudPublisher::new(bus, sim)?;
    // The 2D laser's scans, with the laser on (the controller's table choice reads them).
    let mut scans_out = match sim.laser_scan() {
        Some(_) => Some(bus.publisher::<LaserScan>()?),
        None => None,
    };
    let mut new_scan = false;
    let mut flippers_in = bus.subscriber::<FlipperCommand>()?;
    let mut traction_in = bus.subscriber::<TractionCommand>()?;
    let mut status_in = bus.subscriber::<ControllerStatus>()?;
    let step_ns = sim.dt_ns() * u64::from(steps_per_tick);
    let mut clock = ClockOwner::lock_step(bus, participants, step_ns, timeout)?;
    clock.wait_for_participants()?;
    let mut samples = Vec::new();
    while !evaluator.done() {
        joints_out.publish(sim.joint_state())?;
        imu_out.publish(sim.imu())?;
        truth_out.publish(sim.ground_truth())?;
        clouds_out.publish(sim)?;
        if let (Some(out), Some(scan), true) = (&mut scans_out, sim.laser_scan(), new_scan) {
            out.publish(scan)?;
        }
        new_scan = false;
        clock.tick()?;
        if let Some(c) = flippers_in.receive_latest()? {
            sim.set_flipper_speeds(c.speed)?;
        }
        if let Some(c) = traction_in.receive_latest()? {
            sim.set_wheel_speeds(c.speed)?;
        }
        let t = sim.time_ns() as f64 * 1e-9;
        let pose = sim.pose();
        let position: [f64; 3] = pose.translation.into();
        if let Some(s) = status_in.receive_latest()? {
            evaluator.observe_command(&s.command);
            // The sequence latched Fault: the controller halted the robot.
            if s.state() == Ok(NegotiationState::Fault) {
                evaluator.observe_halt();
            }
            samples.push(Sample {
                t,
                state: s.state().ok(),
                reference: s.reference,
                output: s.output,
                predicted: s.predicted,
                command: s.command,
                position,
                pitch: pose.rpy().y,
                flippers: sim.flipper_angles(),
                wheels_on_ground: sim.wheels_on_ground(),
            });
        }
        for _ in 0..steps_per_tick {
            let readings = sim.step();
            clouds_out.completed(readings.point_cloud);
            new_scan |= readings.laser_scan;
            evaluator.observe(&observation(sim));
        }
        progress(sim.time_ns() as f64 * 1e-9);
    }
    Ok(samples)
}

/// What the success criteria look at in the state of `sim` (after a physics step).
pub(crate) fn observation(sim: &Sim) -> Observation {
    let pose = sim.pose();
    let wheel_x = sim
        .geometry()
        .modules
        .each_ref()
        .map(|m| pose.transform_point(&m.wheel_center).x);
    let rpy = pose.rpy();
    Observation {
        t: sim.time_ns() as f64 * 1e-9,
        position: pose.translation.into(),
        roll: rpy.x,
        pitch: rpy.y,
        clearance: sim.chassis_clearance(),
        touching: sim.chassis_touches_obstacle(),
        wheels: sim.wheels_on_ground(),
        wheel_x,
    }
}
