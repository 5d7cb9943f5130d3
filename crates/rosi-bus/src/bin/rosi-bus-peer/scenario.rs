//! The lock-step scenario of the tests: a toy simulation (the clock owner integrates four
//! flipper angles) closed by a controller in another process. Shared by the peer binary and the
//! tests through `#[path]`.

use rosi_bus::{Bus, BusError, ClockOwner, FlipperCommand, Header, JointArray, JointState};
use std::time::Duration;

/// Simulated time per tick, ns.
pub const STEP_NS: u64 = 10_000_000;

/// The lock-step participant that closes the loop.
pub const CONTROLLER: &str = "controller";

/// The controller's law: flipper speeds, rad/s, from the flipper angles. The sine term makes the
/// closed loop sensitive to any lost, late or repeated step.
pub fn flipper_speed(position: [f64; 4]) -> [f64; 4] {
    let target = [0.3, 0.6, 0.9, 1.2];
    std::array::from_fn(|i| -2.0 * (position[i] - target[i]) + 0.3 * (5.0 * position[i]).sin())
}

/// One simulation step of the flipper angles under the commanded speeds.
pub fn step(position: [f64; 4], speed: [f64; 4]) -> [f64; 4] {
    let dt = STEP_NS as f64 * 1e-9;
    std::array::from_fn(|i| position[i] + dt * speed[i])
}

/// Runs `ticks` lock-step ticks as the clock owner under `prefix` and returns the angles after
/// each; `on_tick` sees every tick number. The controller may start before or after.
pub fn simulate(
    prefix: &str,
    ticks: u64,
    mut on_tick: impl FnMut(u64),
) -> Result<Vec<[f64; 4]>, BusError> {
    let bus = Bus::open(prefix, "sim")?;
    let mut states = bus.publisher::<JointState>()?;
    let mut commands = bus.subscriber::<FlipperCommand>()?;
    let mut clock = ClockOwner::lock_step(&bus, &[CONTROLLER], STEP_NS, Duration::from_secs(30))?;
    clock.wait_for_participants()?;
    let mut position = [0.0; 4];
    let mut trajectory = Vec::new();
    for k in 0..ticks {
        states.publish(&JointState {
            header: Header::at(k * STEP_NS),
            flippers: JointArray {
                position,
                ..JointArray::default()
            },
            ..JointState::default()
        })?;
        let tick = clock.tick()?;
        let command = commands
            .receive()?
            .ok_or_else(|| BusError::Protocol(format!("no command for tick {k}")))?;
        if command.header.stamp_ns != tick.header.stamp_ns || commands.receive()?.is_some() {
            return Err(BusError::Protocol(format!("wrong commands for tick {k}")));
        }
        position = step(position, command.speed);
        trajectory.push(position);
        on_tick(k);
    }
    Ok(trajectory)
}
