//! Telemetry-in to command-out latency of the driver over DDS, on loopback inside a network
//! namespace that the bench creates (and deletes) itself: nothing reaches the host network.
//!
//! ```text
//! rosi-driver-bench [--samples N] [--rate HZ] [--domain ID]
//! ```
//!
//! A ROS 2 "robot" node (ros2-client, its own DDS participant) publishes flipper positions
//! at `--rate` (default 40 Hz). The bridge maps them onto the bus; an echo controller answers
//! each `JointState` with a `FlipperCommand`; the bridge sends it through the watchdog and
//! limits to DDS; the robot times publication to reception of the non-zero command. Prints
//! the median, p99 and maximum. Needs root (or CAP_SYS_ADMIN) and `ip`.

use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher,
    QosProfile, Subscription,
};
use rosi_bus::{Bus, FlipperCommand, JointState, unique_prefix};
use rosi_driver::msg::RosMessage;
use rosi_driver::msg::rosi_interfaces::{RosiJoint, RosiJointArray};
use rosi_driver::msg::std_msgs::Header;
use rosi_driver::netns::NetNs;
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

/// The robot's side: a ROS 2 node with its spinner running, a telemetry publisher and a
/// command subscription on the profile's topics.
struct Robot {
    telemetry: Publisher<RosiJointArray>,
    commands: Subscription<RosiJointArray>,
    _node: Node,
}

fn ros_qos(reliable: bool) -> QosProfile {
    let q = QosProfile::subscription_default()
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 });
    if reliable {
        q.reliability_reliable(WhenFull::Wait(Duration::from_millis(5)))
    } else {
        q.reliability_best_effort()
    }
}

/// Turns an error of `what` into a message.
fn failed<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> String + '_ {
    move |e| format!("{what}: {e:?}")
}

impl Robot {
    fn new(profile: &Profile) -> Result<Robot, String> {
        let context = Context::with_options(ContextOptions::new().domain_id(profile.ros.domain_id))
            .map_err(failed("context"))?;
        let name = NodeName::new("/", "rosi_bench_robot").map_err(failed("node name"))?;
        let mut node = context
            .new_node(name, NodeOptions::new().enable_rosout(false))
            .map_err(failed("node"))?;
        let spinner = node.spinner().map_err(failed("spinner"))?;
        std::thread::spawn(move || futures::executor::block_on(spinner.spin()));
        let def = RosiJointArray::DEFINITION;
        let topic = |name: &str, qos: &QosProfile| {
            let parsed = Name::parse(name).map_err(failed(name))?;
            node.create_topic(&parsed, MessageTypeName::new(def.package, def.name), qos)
                .map_err(failed(name))
        };
        let sensor = ros_qos(false);
        let command = ros_qos(true);
        let telemetry_topic = topic(&profile.topics.arms_joints_position, &sensor)?;
        let command_topic = topic(&profile.topics.arms_speed, &command)?;
        let telemetry = node
            .create_publisher(&telemetry_topic, Some(sensor))
            .map_err(failed("publisher"))?;
        let commands = node
            .create_subscription(&command_topic, Some(command))
            .map_err(failed("subscription"))?;
        Ok(Robot {
            telemetry,
            commands,
            _node: node,
        })
    }

    fn publish(&self) -> Result<(), String> {
        let joints = (1..=4)
            .map(|node_id| RosiJoint {
                node_id,
                joint_var: 0.8,
            })
            .collect();
        self.telemetry
            .publish(RosiJointArray {
                header: Header::now(""),
                joint_array: joints,
            })
            .map_err(|e| format!("publish: {e:?}"))
    }

    /// Waits up to `timeout` for a command with a non-zero speed; returns when it arrived.
    fn answer(
        &mut self,
        poll: &mut Poll,
        events: &mut Events,
        timeout: Duration,
    ) -> Option<Instant> {
        let deadline = Instant::now() + timeout;
        loop {
            while let Ok(Some((msg, _))) = self.commands.take() {
                if msg.joint_array.iter().any(|j| j.joint_var != 0.0) {
                    return Some(Instant::now());
                }
            }
            let left = deadline.checked_duration_since(Instant::now())?;
            poll.poll(events, Some(left)).ok()?;
        }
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
    let mut robot = Robot::new(&profile)?;
    let mut poll = Poll::new().map_err(|e| e.to_string())?;
    poll.registry()
        .register(&mut robot.commands, Token(0), Interest::READABLE)
        .map_err(|e| e.to_string())?;
    let mut events = Events::with_capacity(8);
    let period = Duration::from_secs_f64(1.0 / args.rate);

    // Discovery: publish at the rate until the first non-zero answer.
    let start = Instant::now();
    loop {
        robot.publish()?;
        if robot.answer(&mut poll, &mut events, period).is_some() {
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
        while let Ok(Some(_)) = robot.commands.take() {}
        let sent = Instant::now();
        robot.publish()?;
        match robot.answer(&mut poll, &mut events, ANSWER_TIMEOUT) {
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
