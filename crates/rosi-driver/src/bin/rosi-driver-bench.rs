//! Telemetry-in to command-out latency of the driver over DDS, on loopback inside a network
//! namespace that the bench creates (and deletes) itself: nothing reaches the host network.
//!
//! ```text
//! rosi-driver-bench [--samples N] [--rate HZ] [--domain ID]
//! ```
//!
//! A ROS 2 "robot" node ([`RobotEndpoint`], its own DDS participant) publishes flipper positions
//! at `--rate` (default 40 Hz). The bridge maps them onto the bus; an echo controller answers
//! each `JointState` with a `FlipperCommand`; the bridge sends it through the watchdog and
//! limits to DDS; the robot times publication to reception of the non-zero command. Prints
//! the median, p99 and maximum. Needs root (or CAP_SYS_ADMIN) and `ip`.

use rosi_bus::{Bus, FlipperCommand, JointState, unique_prefix};
use rosi_driver::netns::NetNs;
use rosi_driver::robot::RobotEndpoint;
use rosi_driver::{Bridge, Profile};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Set in the environment of the bench's second run, inside the namespace.
const INSIDE: &str = "ROSI_DRIVER_BENCH_NETNS";
/// The echo controller's flipper speed, rad/s.
const ECHO_SPEED: f64 = 0.1;
/// Longest wait for one answer before the sample counts as lost.
const ANSWER_TIMEOUT: Duration = Duration::from_millis(200);
/// Longest wait for discovery and the first answer.
const DISCOVERY_TIMEOUT: Duration = Duration::from_secs(30);

struct Args {
    samples: usize,
    rate: f64,
    domain: u16,
}

fn parse_args() -> Result<Args, String> {
    let mut args = Args {
        samples: 400,
        rate: 40.0,
        domain: 87,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let value = it.next().ok_or_else(|| format!("{flag} needs a value"))?;
        let bad = |e: &dyn std::fmt::Display| format!("{flag} {value}: {e}");
        match flag.as_str() {
            "--samples" => args.samples = value.parse().map_err(|e| bad(&e))?,
            "--rate" => args.rate = value.parse().map_err(|e| bad(&e))?,
            "--domain" => args.domain = value.parse().map_err(|e| bad(&e))?,
            other => return Err(format!("unknown argument {other}")),
        }
    }
    if args.samples == 0 || !(args.rate > 0.0 && args.rate <= 1000.0) {
        return Err("--samples must be positive and --rate within 0..1000 Hz".into());
    }
    Ok(args)
}

/// The robot's flipper positions, project convention, rad (within the limits, so the echo
/// speed passes them).
const ROBOT_ANGLES: [f64; 4] = [0.3; 4];

/// Publishes one telemetry sample: flipper positions (the bridge answers those).
fn publish(robot: &RobotEndpoint) -> Result<(), String> {
    let mut joints = JointState::default();
    joints.flippers.position = ROBOT_ANGLES;
    robot.publish_joints(&joints).map_err(|e| e.to_string())
}

/// Waits up to `timeout` for a flipper command with a non-zero speed; returns when it arrived.
fn answer(robot: &mut RobotEndpoint, timeout: Duration) -> Result<Option<Instant>, String> {
    let deadline = Instant::now() + timeout;
    loop {
        if let Some(speed) = robot.take_commands().flipper
            && speed.iter().any(|&u| u != 0.0)
        {
            return Ok(Some(Instant::now()));
        }
        let Some(left) = deadline.checked_duration_since(Instant::now()) else {
            return Ok(None);
        };
        robot.wait(left).map_err(|e| e.to_string())?;
    }
}

/// Answers every `JointState` with a `FlipperCommand` of [`ECHO_SPEED`].
fn echo_controller(bus: Bus, stop: &AtomicBool) -> Result<(), rosi_bus::BusError> {
    let mut joints = bus.subscriber::<JointState>()?;
    let mut commands = bus.publisher::<FlipperCommand>()?;
    while !stop.load(Ordering::SeqCst) {
        if let Some(js) = joints.wait(Duration::from_millis(20))? {
            commands.publish(&FlipperCommand {
                header: js.header,
                speed: [ECHO_SPEED; 4],
            })?;
        }
    }
    Ok(())
}

fn percentile(sorted: &[Duration], p: f64) -> Duration {
    let rank = (p * (sorted.len() - 1) as f64).round() as usize;
    sorted[rank.min(sorted.len() - 1)]
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn measure(args: &Args) -> Result<(), String> {
    let mut profile = Profile::rosi().map_err(|e| e.to_string())?;
    profile.ros.domain_id = args.domain;
    let prefix = unique_prefix("driver-bench");
    let bridge = Bridge::start(&profile, &prefix).map_err(|e| e.to_string())?;
    let stop = Arc::new(AtomicBool::new(false));
    let controller = {
        let stop = Arc::clone(&stop);
        rosi_bus::spawn(&prefix, "echo-controller", move |bus| {
            echo_controller(bus, &stop)
        })
    };
    let mut robot =
        RobotEndpoint::start(&profile, "rosi_bench_robot").map_err(|e| e.to_string())?;
    let period = Duration::from_secs_f64(1.0 / args.rate);

    // Discovery: publish at the rate until the first non-zero answer.
    let start = Instant::now();
    loop {
        publish(&robot)?;
        if answer(&mut robot, period)?.is_some() {
            break;
        }
        if start.elapsed() > DISCOVERY_TIMEOUT {
            return Err(format!(
                "no answer within {DISCOVERY_TIMEOUT:?} (discovery failed)"
            ));
        }
    }
    println!(
        "discovery and first answer after {:.1} s",
        start.elapsed().as_secs_f64()
    );

    let mut latencies = Vec::with_capacity(args.samples);
    let mut lost = 0;
    let mut next = Instant::now() + period;
    for _ in 0..args.samples {
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
        next += period;
        // Drop answers to earlier samples that arrived late.
        robot.take_commands();
        let sent = Instant::now();
        publish(&robot)?;
        match answer(&mut robot, ANSWER_TIMEOUT)? {
            Some(at) => latencies.push(at - sent),
            None => lost += 1,
        }
    }
    stop.store(true, Ordering::SeqCst);
    let _ = controller.join();
    bridge.shutdown().map_err(|e| e.to_string())?;
    if latencies.is_empty() {
        return Err("every sample was lost".into());
    }
    latencies.sort();
    println!(
        "rosi-driver telemetry-in -> command-out over DDS (loopback in a netns), {} samples at {} Hz: \
         median {:.3} ms, p99 {:.3} ms, max {:.3} ms, lost {lost} (target p99 <= 5 ms)",
        latencies.len(),
        args.rate,
        ms(percentile(&latencies, 0.5)),
        ms(percentile(&latencies, 0.99)),
        ms(latencies[latencies.len() - 1]),
    );
    Ok(())
}

/// Re-runs this binary inside a fresh network namespace.
fn run_in_namespace() -> Result<ExitCode, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let ns =
        NetNs::create("bench").map_err(|e| format!("{e} (the bench needs root and iproute2)"))?;
    let status = ns
        .command(exe)
        .args(std::env::args().skip(1))
        .env(INSIDE, ns.name())
        .status()
        .map_err(|e| e.to_string())?;
    Ok(if status.success() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

fn main() -> ExitCode {
    rosi_driver::logging::init_stderr(log::Level::Warn);
    let result = match parse_args() {
        Err(e) => Err(e),
        Ok(_) if std::env::var_os(INSIDE).is_none() => run_in_namespace(),
        Ok(args) => measure(&args).map(|()| ExitCode::SUCCESS),
    };
    result.unwrap_or_else(|e| {
        eprintln!("rosi-driver-bench: {e}");
        ExitCode::FAILURE
    })
}
