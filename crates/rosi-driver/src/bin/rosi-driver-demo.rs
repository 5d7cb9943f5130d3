//! Runs the bridge with a trivial fixed command source on the bus, to prove the DDS path and
//! the watchdog end to end (the interop test's answering side until `rosi-cli run` is wired).
//!
//! ```text
//! rosi-driver-demo [--profile FILE] [--domain ID] [--flipper-speed RAD_S]
//!                  [--wheel-speed RAD_S] [--duration S]
//! ```
//!
//! The source publishes a `FlipperCommand` and a `TractionCommand` with the given speeds
//! (project convention, rad/s) at 40 Hz. The bridge runs until standard input closes or
//! `--duration` passes, then sends zero speeds and prints its counters as one `stats:` line.
//! Speaks DDS: run it only inside a network namespace (see `rosi_driver::netns`).

use rosi_bus::{Bus, FlipperCommand, Header, TractionCommand, unique_prefix};
use rosi_driver::clock::monotonic_ns;
use rosi_driver::{Bridge, BridgeStats, Profile};
use std::io::Read;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

const PERIOD: Duration = Duration::from_millis(25);

struct Args {
    profile: Option<String>,
    domain: Option<u16>,
    flipper_speed: f64,
    wheel_speed: f64,
    duration: Duration,
}

fn parse_args() -> Result<Args, String> {
    let mut args = Args {
        profile: None,
        domain: None,
        flipper_speed: 0.2,
        wheel_speed: 2.0,
        duration: Duration::from_secs(3600),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        let number = |v: String| v.parse::<f64>().map_err(|e| format!("{flag} {v}: {e}"));
        match flag.as_str() {
            "--profile" => args.profile = Some(value()?),
            "--domain" => {
                let v = value()?;
                args.domain = Some(v.parse().map_err(|e| format!("--domain {v}: {e}"))?);
            }
            "--flipper-speed" => args.flipper_speed = number(value()?)?,
            "--wheel-speed" => args.wheel_speed = number(value()?)?,
            "--duration" => {
                let s = number(value()?)?;
                args.duration =
                    Duration::try_from_secs_f64(s).map_err(|e| format!("--duration: {e}"))?;
            }
            other => return Err(format!("unknown argument {other}")),
        }
    }
    Ok(args)
}

/// Publishes the fixed commands every [`PERIOD`] until `stop`.
fn fixed_source(
    bus: Bus,
    flipper: f64,
    wheel: f64,
    stop: &AtomicBool,
) -> Result<(), rosi_bus::BusError> {
    let mut flippers = bus.publisher::<FlipperCommand>()?;
    let mut wheels = bus.publisher::<TractionCommand>()?;
    let mut next = Instant::now();
    while !stop.load(Ordering::SeqCst) {
        let header = Header::at(monotonic_ns());
        flippers.publish(&FlipperCommand {
            header,
            speed: [flipper; 4],
        })?;
        wheels.publish(&TractionCommand {
            header,
            speed: [wheel; 4],
        })?;
        next += PERIOD;
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
    }
    Ok(())
}

fn print_stats(stats: &BridgeStats) {
    let topics = [
        ("arms_joints_position", &stats.arms_joints_position),
        ("traction_joints_velocity", &stats.traction_joints_velocity),
        ("imu", &stats.imu),
        ("point_cloud", &stats.point_cloud),
        ("laser_scan", &stats.laser_scan),
    ];
    let mut line = String::from("stats:");
    for (name, t) in topics {
        line.push_str(&format!(
            " {name}.received={} {name}.dropped={}",
            t.received.load(Ordering::Relaxed),
            t.dropped.load(Ordering::Relaxed)
        ));
    }
    line.push_str(&format!(
        " flipper_commands={} traction_commands={} zero_commands={} limited_commands={}",
        stats.flipper_commands.load(Ordering::Relaxed),
        stats.traction_commands.load(Ordering::Relaxed),
        stats.zero_commands.load(Ordering::Relaxed),
        stats.limited_commands.load(Ordering::Relaxed),
    ));
    println!("{line}");
}

fn run(args: Args) -> Result<(), String> {
    let mut profile = match &args.profile {
        Some(path) => Profile::load(path),
        None => Profile::rosi(),
    }
    .map_err(|e| e.to_string())?;
    if let Some(domain) = args.domain {
        profile.ros.domain_id = domain;
    }
    let prefix = unique_prefix("driver-demo");
    let bridge = Bridge::start(&profile, &prefix).map_err(|e| e.to_string())?;
    let stop = Arc::new(AtomicBool::new(false));
    let source = {
        let stop = Arc::clone(&stop);
        let (f, w) = (args.flipper_speed, args.wheel_speed);
        rosi_bus::spawn(&prefix, "fixed-source", move |bus| {
            fixed_source(bus, f, w, &stop)
        })
    };
    // Standard input closing (or the duration) ends the run.
    let (done_tx, done_rx) = std::sync::mpsc::channel::<()>();
    std::thread::spawn(move || {
        let mut sink = Vec::new();
        let _ = std::io::stdin().read_to_end(&mut sink);
        let _ = done_tx.send(());
    });
    log::info!(
        "rosi-driver-demo running on DDS domain {}",
        profile.ros.domain_id
    );
    let _ = done_rx.recv_timeout(args.duration);
    stop.store(true, Ordering::SeqCst);
    let source = source
        .join()
        .map_err(|_| "command source panicked".to_string())?;
    let stats = Arc::clone(bridge.stats());
    let bridge = bridge.shutdown();
    print_stats(&stats);
    source.map_err(|e| e.to_string())?;
    bridge.map_err(|e| e.to_string())
}

fn main() -> ExitCode {
    rosi_driver::logging::init_stderr(log::Level::Info);
    match parse_args().and_then(run) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rosi-driver-demo: {e}");
            ExitCode::FAILURE
        }
    }
}
