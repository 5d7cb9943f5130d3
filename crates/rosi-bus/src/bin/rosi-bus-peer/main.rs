//! A second process for the two-process tests of rosi-bus (not a user tool):
//!
//! - `rosi-bus-peer echo <prefix> <topic> <count>`: republishes `count` messages of the type of
//!   `<topic>` from `<prefix>/<topic>` to `<prefix>/<topic>/echo`, then waits for the sender to
//!   leave;
//! - `rosi-bus-peer open <prefix> <topic> <as-topic>`: opens `<as-topic>` with the type of
//!   `<topic>` and prints the error;
//! - `rosi-bus-peer controller <prefix>`: the lock-step participant of the [`scenario`]: it
//!   answers each `JointState` with [`scenario::flipper_speed`] as a `FlipperCommand`;
//! - `rosi-bus-peer sim <prefix>`: the clock owner of the [`scenario`], ticking until killed;
//!   prints `running` after 10 ticks;
//! - `rosi-bus-peer hold <prefix>`: publishes a `JointState` every 10 ms until killed;
//! - `rosi-bus-peer burn <seconds>`: loads every CPU.
//!
//! Each mode prints `ready` on stdout once its ports exist.

use rosi_bus::{
    Bus, BusError, ClockAck, ClockParticipant, ControllerStatus, FlipperCommand, GroundTruth,
    Header, Imu, JointState, LaserScan, Liveness, Message, Odometry, PointCloud, Subscriber,
    TractionCommand,
};
use std::process::ExitCode;

mod scenario;
use std::time::{Duration, Instant};

const TIMEOUT: Duration = Duration::from_secs(20);

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let result = match args.as_slice() {
        ["echo", prefix, topic, count] => match count.parse() {
            Ok(count) => echo_topic(prefix, topic, count),
            Err(e) => Err(format!("bad count {count:?}: {e}")),
        },
        ["open", prefix, topic, as_topic] => open_topic(prefix, topic, as_topic),
        ["controller", prefix] => controller(prefix).map_err(|e| e.to_string()),
        ["sim", prefix] => sim(prefix).map_err(|e| e.to_string()),
        ["hold", prefix] => hold(prefix).map_err(|e| e.to_string()),
        ["burn", seconds] => match seconds.parse() {
            Ok(s) => {
                burn(Duration::from_secs_f64(s));
                Ok(())
            }
            Err(e) => Err(format!("bad duration {seconds:?}: {e}")),
        },
        _ => Err(format!("unknown arguments {args:?}")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rosi-bus-peer: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Calls `$f::<T>($args)` with `T` the message type of topic `$topic`.
macro_rules! for_topic {
    ($topic:expr, $f:ident($($arg:expr),*)) => {
        match $topic {
            "joint_state" => $f::<JointState>($($arg),*),
            "imu" => $f::<Imu>($($arg),*),
            "flipper_command" => $f::<FlipperCommand>($($arg),*),
            "traction_command" => $f::<TractionCommand>($($arg),*),
            "point_cloud" => $f::<PointCloud>($($arg),*),
            "laser_scan" => $f::<LaserScan>($($arg),*),
            "odometry" => $f::<Odometry>($($arg),*),
            "controller_status" => $f::<ControllerStatus>($($arg),*),
            "ground_truth" => $f::<GroundTruth>($($arg),*),
            "clock" => $f::<rosi_bus::Clock>($($arg),*),
            "clock_ack" => $f::<ClockAck>($($arg),*),
            other => Err(BusError::Protocol(format!("unknown topic {other}"))),
        }
    };
}

fn echo_topic(prefix: &str, topic: &str, count: usize) -> Result<(), String> {
    let bus = Bus::open(prefix, "echo").map_err(|e| e.to_string())?;
    for_topic!(topic, echo(&bus, count)).map_err(|e| e.to_string())
}

fn echo<T: Message>(bus: &Bus, count: usize) -> Result<(), BusError> {
    let mut input = bus.subscriber::<T>()?;
    let mut output = bus.publisher_on::<T>(&format!("{}/echo", T::TOPIC))?;
    output.wait_for_subscribers(1, TIMEOUT)?;
    println!("ready");
    for _ in 0..count {
        let message = input
            .wait(TIMEOUT)?
            .ok_or_else(|| timeout(input.service()))?;
        let mut loan = output.loan()?;
        loan.copy_from(&message);
        loan.send()?;
    }
    // Samples of a publisher that leaves are discarded: stay until the sender is done.
    wait_until_gone(&mut input)
}

/// Waits until the publishers of `subscriber` have gone.
fn wait_until_gone<T: Message>(subscriber: &mut Subscriber<T>) -> Result<(), BusError> {
    let start = Instant::now();
    while subscriber.liveness(TIMEOUT) != Liveness::Gone {
        if start.elapsed() > TIMEOUT {
            return Err(timeout(subscriber.service()));
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    Ok(())
}

fn open_topic(prefix: &str, topic: &str, as_topic: &str) -> Result<(), String> {
    let bus = Bus::open(prefix, "open").map_err(|e| e.to_string())?;
    println!("ready");
    for_topic!(topic, open(&bus, as_topic)).map_err(|e| e.to_string())
}

fn open<T: Message>(bus: &Bus, topic: &str) -> Result<(), BusError> {
    bus.subscriber_on::<T>(topic).map(drop)
}

fn controller(prefix: &str) -> Result<(), BusError> {
    let bus = Bus::open(prefix, scenario::CONTROLLER)?;
    let mut states = bus.subscriber::<JointState>()?;
    let mut commands = bus.publisher::<FlipperCommand>()?;
    println!("ready");
    let mut clock = ClockParticipant::join(&bus, scenario::CONTROLLER, TIMEOUT)?;
    loop {
        let tick = match clock.next_tick() {
            Ok(tick) => tick,
            Err(BusError::Gone { .. }) => return Ok(()),
            Err(e) => return Err(e),
        };
        let state = states
            .receive()?
            .ok_or_else(|| BusError::Protocol(format!("no joint state for tick {}", tick.tick)))?;
        if state.header.stamp_ns != tick.header.stamp_ns {
            return Err(BusError::Protocol(format!(
                "joint state at {} ns for tick at {} ns",
                state.header.stamp_ns, tick.header.stamp_ns
            )));
        }
        commands.publish(&FlipperCommand {
            header: Header::at(tick.header.stamp_ns),
            speed: scenario::flipper_speed(state.flippers.position),
        })?;
        clock.ack(&tick)?;
    }
}

fn sim(prefix: &str) -> Result<(), BusError> {
    println!("ready");
    scenario::simulate(prefix, u64::MAX, |tick| {
        if tick == 10 {
            println!("running");
        }
    })
    .map(drop)
}

fn hold(prefix: &str) -> Result<(), BusError> {
    let bus = Bus::open(prefix, "hold")?;
    let mut publisher = bus.publisher::<JointState>()?;
    let _subscriber = bus.subscriber::<JointState>()?;
    println!("ready");
    let start = Instant::now();
    loop {
        publisher.publish(&JointState {
            header: Header::at(start.elapsed().as_nanos() as u64),
            ..JointState::default()
        })?;
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn burn(duration: Duration) {
    println!("ready");
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let start = Instant::now();
    let workers: Vec<_> = (0..threads)
        .map(|_| {
            std::thread::spawn(move || {
                let mut x = 1u64;
                while start.elapsed() < duration {
                    for _ in 0..10_000 {
                        x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
                    }
                    std::hint::black_box(x);
                }
            })
        })
        .collect();
    for worker in workers {
        let _ = worker.join();
    }
}

fn timeout(what: &str) -> BusError {
    BusError::Timeout {
        what: what.to_owned(),
        timeout: TIMEOUT,
    }
}
