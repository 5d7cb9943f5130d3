//! `rosi-cli run` and `rosi-cli sim --ros2` over DDS, each DDS process inside a network
//! namespace the test creates and deletes (loopback only, multicast on `lo`), on a DDS domain
//! of its own:
//!
//! - interop: a Cyclone DDS participant (python `cyclonedds`, the rosi-driver peer script)
//!   plays the robot and `rosi-cli run` answers;
//! - a robot clock 0.3 s behind: held for stale telemetry, until the profile stamps at
//!   reception;
//! - end to end: `rosi-cli sim --ros2` plays the robot and `rosi-cli run --record` controls it
//!   and records the bus into a bag, finished on SIGINT, that `rosi-cli replay` replays.
//!
//! All use a profile with inverted joints, so a sign error anywhere shows. Each skips with a
//! reason when its peer (the python with cyclonedds, see crates/rosi-driver/ci/install-peers.sh)
//! or the rights to create a namespace are missing, unless `ROSI_REQUIRE_PEERS=1`.

use rosi_bag::{Bag, BagTopic};
use rosi_bus::{ControllerStatus, FlipperCommand, Imu, JointState, LaserScan, TractionCommand};
use rosi_cli::replay::{ReplayOptions, replay};
use rosi_cli::sim::{ControllerKind, RunConfig};
use rosi_driver::netns::NetNs;
use rosi_driver::profile::ROSI_PROFILE_TOML;
use rosi_kinematics::{RobotGeometry, SkidSteer};
use rosi_sim::ScenarioKind;
use serde::Deserialize;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const ROSI_CLI: &str = env!("CARGO_BIN_EXE_rosi-cli");

#[path = "../../../tests/support/peers.rs"]
mod peers;
use peers::require;
#[path = "../../../tests/support/signal.rs"]
mod signal;

/// The python with cyclonedds, or why there is none.
fn peer_python() -> Result<PathBuf, String> {
    peers::peer_python(
        "cyclonedds.domain",
        "crates/rosi-driver/ci/install-peers.sh",
    )
}

/// A child process killed when dropped (so a failing test leaves nothing running).
struct Guarded(Child);

impl Guarded {
    fn spawn(mut command: Command, what: &str) -> Guarded {
        Guarded(
            command
                .stdin(Stdio::null())
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .expect(what),
        )
    }

    /// Sends SIGINT, as Ctrl-C does (`ip netns exec` execs the program: same pid).
    fn interrupt(&self) {
        signal::send(self.0.id(), "INT");
    }
}

impl Drop for Guarded {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The output of a finished child.
struct Finished {
    ok: bool,
    out: String,
    err: String,
}

impl Finished {
    /// The process's output for a failure message, under the name `name`.
    fn context(&self, name: &str) -> String {
        format!("{name} stdout:\n{}\n{name} stderr:\n{}", self.out, self.err)
    }
}

/// Waits for the child, killing it after `timeout`.
fn finish(mut child: Guarded, timeout: Duration) -> Finished {
    let start = Instant::now();
    let ok = loop {
        match child.0.try_wait() {
            Ok(Some(status)) => break status.success(),
            Ok(None) if start.elapsed() < timeout => std::thread::sleep(Duration::from_millis(20)),
            _ => {
                let _ = child.0.kill();
                break false;
            }
        }
    };
    let mut out = String::new();
    let mut err = String::new();
    if let Some(mut s) = child.0.stdout.take() {
        let _ = s.read_to_string(&mut out);
    }
    if let Some(mut s) = child.0.stderr.take() {
        let _ = s.read_to_string(&mut err);
    }
    Finished { ok, out, err }
}

/// The test profile: domain `domain`; flipper 2 inverted with a 45 deg offset (the others as
/// shipped: sign 1, offset -90 deg), the left tracks (modules 3, 4) inverted.
fn test_profile(domain: u16) -> String {
    let replace = [
        ("domain_id = 0", format!("domain_id = {domain}")),
        (
            "module = 2\nnode_id = 2\nsign = 1\noffset_deg = -90.0",
            "module = 2\nnode_id = 2\nsign = -1\noffset_deg = 45.0".to_owned(),
        ),
        (
            "module = 3\nnode_id = 3\nsign = 1\n\n",
            "module = 3\nnode_id = 3\nsign = -1\n\n".to_owned(),
        ),
        (
            "module = 4\nnode_id = 4\nsign = 1\n\n",
            "module = 4\nnode_id = 4\nsign = -1\n\n".to_owned(),
        ),
    ];
    let mut text = ROSI_PROFILE_TOML.to_owned();
    for (from, to) in replace {
        assert!(text.contains(from), "{from}");
        text = text.replacen(from, &to, 1);
    }
    text
}

/// A scratch folder with the test profile of `domain`, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(label: &str, domain: u16) -> Scratch {
        let dir = std::env::temp_dir().join(format!("rosi-cli-{label}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch folder");
        std::fs::write(dir.join("profile.toml"), test_profile(domain)).expect("profile");
        Scratch(dir)
    }

    fn profile(&self) -> PathBuf {
        self.0.join("profile.toml")
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// `rosi-cli run --profile PROFILE ARGS...` inside `ns`.
fn rosi_cli_run(ns: &NetNs, profile: &Path, args: &[&str]) -> Guarded {
    let mut command = ns.command(ROSI_CLI);
    command.arg("run").arg("--profile").arg(profile).args(args);
    Guarded::spawn(command, "rosi-cli run")
}

/// Stops `rosi-cli run` with SIGINT and checks that it left cleanly, zero speeds sent;
/// returns it and `context` followed by its output.
fn stop_run(run: Guarded, context: &str) -> (Finished, String) {
    run.interrupt();
    let run = finish(run, Duration::from_secs(15));
    let context = format!("{context}\n{}", run.context("run"));
    assert!(run.ok, "rosi-cli run failed on SIGINT\n{context}");
    assert!(
        run.err.contains("rosi-driver stopped: zero speeds sent"),
        "{context}"
    );
    (run, context)
}

#[derive(Debug, Deserialize)]
struct Stream {
    alive: Vec<Vec<(i64, f64)>>,
    alive_count: usize,
    after_silence: Vec<(f64, bool)>,
}

#[derive(Debug, Deserialize)]
struct PeerReport {
    period_ms: f64,
    arms: Stream,
    traction: Stream,
}

/// The forward speed of the interop run, m/s.
const INTEROP_SPEED: f64 = 0.1;

/// The Cyclone DDS robot (the rosi-driver peer script, `robot_peer.py`) on `domain` inside
/// `ns`, with `args`, run to its end (at most a minute). Its raw flipper angles of nodes 1..4
/// are 120 deg (project 30 deg) but node 4 at its upper limit (raw 160 deg, project 70 deg),
/// where a push toward the ground would drive it past the limit; node 2 (sign -1, offset
/// 45 deg) at raw 15 deg is at project 30 deg too.
fn robot_peer(ns: &NetNs, python: &Path, domain: u16, args: &[&str]) -> Finished {
    // Cyclone DDS on the namespace's loopback, multicast enabled.
    let cyclone = "<CycloneDDS><Domain><General><Interfaces>\
        <NetworkInterface name=\"lo\" multicast=\"true\"/></Interfaces></General></Domain></CycloneDDS>";
    let angles = [120f64, 15.0, 120.0, 160.0].map(f64::to_radians);
    let angles = angles.map(|a| a.to_string()).join(",");
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../rosi-driver/tests/peers/robot_peer.py"
    );
    let mut peer = ns.command(python);
    peer.arg(script)
        .args(["--domain", &domain.to_string(), "--angles", &angles])
        .args(args)
        .env("CYCLONEDDS_URI", cyclone);
    finish(
        Guarded::spawn(peer, "the cyclonedds peer"),
        Duration::from_secs(60),
    )
}

#[test]
fn cyclone_dds_robot_gets_typed_signed_commands_from_rosi_cli_run_and_zeros_when_silent() {
    let Some(python) = require(peer_python()) else {
        return;
    };
    let Some(ns) = require(NetNs::create("cli-interop").map_err(|e| e.to_string())) else {
        return;
    };
    let domain = 44;
    let scratch = Scratch::new("interop", domain);
    let bag = scratch.0.join("interop.mcap");
    let run = rosi_cli_run(
        &ns,
        &scratch.profile(),
        &[
            "--preset",
            "step",
            "--speed",
            &INTEROP_SPEED.to_string(),
            "--record",
            &bag.to_string_lossy(),
        ],
    );
    let imu_age = IMU_AGE_S.to_string();
    let peer = robot_peer(
        &ns,
        &python,
        domain,
        &["--imu-age", &imu_age, "--zero-traction-stamps"],
    );
    let (run, context) = stop_run(run, &peer.context("peer"));
    assert!(peer.ok, "the peer failed\n{context}");
    let report: PeerReport =
        serde_json::from_str(peer.out.trim()).unwrap_or_else(|e| panic!("{e}\n{context}"));

    // Correctly typed (Cyclone decoded them as rosi_interfaces RosiJointArray) and signed:
    // raw = sign * project speed. The tracks drive forward at the speed asked for, plus the
    // tip feedforward of the raising flippers (rosi-pfc `DriveConfig`): the front tracks
    // faster, the rear slower, by d sin(theta) |u| over lambda r_eff (project 30 deg, node 4
    // at 70 deg; u from node 1, whose sign is +1).
    assert!(report.arms.alive_count >= 20, "{context}");
    assert!(report.traction.alive_count >= 20, "{context}");
    let u = report.arms.alive[0][0].1;
    assert!(
        u < 0.0,
        "the flippers raise toward A's lift: {u}\n{context}"
    );
    let geometry = RobotGeometry::rosi();
    let drive = SkidSteer::from_geometry(&geometry);
    let wheel = drive.wheel_speeds(INTEROP_SPEED, 0.0).right;
    let tip = |deg: f64| {
        let speed = geometry.flipper_length * deg.to_radians().sin() * u.abs();
        drive.wheel_speeds(speed, 0.0).right
    };
    let expected_traction = [
        (1, wheel + tip(30.0)),
        (2, wheel - tip(30.0)),
        (3, -(wheel + tip(30.0))),
        (4, -(wheel - tip(70.0))),
    ];
    for cmd in &report.traction.alive {
        assert_eq!(cmd.len(), 4, "{context}");
        for (&(id, got), (want_id, want)) in cmd.iter().zip(expected_traction) {
            assert_eq!(id, want_id, "{context}");
            assert!((got - want).abs() < 1e-9, "{cmd:?}\n{context}");
        }
    }
    // Flippers: the controller moves all four alike (project speed u); node 2 is inverted,
    // and node 4, at its upper limit, is held by the driver if u pushes it further.
    for cmd in &report.arms.alive {
        let ids: Vec<i64> = cmd.iter().map(|&(id, _)| id).collect();
        assert_eq!(ids, [1, 2, 3, 4], "{context}");
        let u = cmd[0].1;
        assert!(u != 0.0, "{cmd:?}\n{context}");
        assert!((cmd[1].1 + u).abs() < 1e-9, "{cmd:?}\n{context}");
        assert!((cmd[2].1 - u).abs() < 1e-9, "{cmd:?}\n{context}");
        let node4 = if u > 0.0 { 0.0 } else { u };
        assert!((cmd[3].1 - node4).abs() < 1e-9, "{cmd:?}\n{context}");
    }

    // Silence: the first zero within 100 ms of the first missed telemetry (one period after
    // the last), not before the newest sample is 100 ms old by its stamp (the controller's
    // staleness limit and the watchdog's timeout; the IMU's samples are `IMU_AGE_S` old on
    // publication), and nothing but zeros afterwards.
    let earliest_ms = 95.0 - IMU_AGE_S * 1e3;
    for (name, stream) in [("flipper", &report.arms), ("traction", &report.traction)] {
        let first_zero = stream
            .after_silence
            .iter()
            .position(|&(_, nonzero)| !nonzero)
            .unwrap_or_else(|| panic!("no zero {name} command after silence\n{context}"));
        let at = stream.after_silence[first_zero].0;
        assert!(
            at <= report.period_ms + 100.0,
            "{name}: first zero at {at} ms\n{context}"
        );
        assert!(
            at >= earliest_ms,
            "{name}: zero too early, at {at} ms\n{context}"
        );
        assert!(
            stream.after_silence[first_zero..]
                .iter()
                .all(|&(_, nonzero)| !nonzero),
            "{name}: non-zero after the stop\n{context}"
        );
        eprintln!("{name} commands zero {at:.1} ms after the last telemetry");
    }

    // The bad messages: counted, dropped, logged naming the topic; the IMU went through.
    let stats = run
        .out
        .lines()
        .find_map(|l| l.strip_prefix("stats:"))
        .unwrap_or_else(|| panic!("no stats line\n{context}"));
    let value = |key: &str| -> u64 {
        stats
            .split_whitespace()
            .find_map(|kv| kv.strip_prefix(&format!("{key}=")))
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no {key} in stats\n{context}"))
    };
    assert_eq!(value("arms_joints_position.dropped"), 2, "{context}");
    assert!(value("imu.received") >= 20, "{context}");
    assert_eq!(value("imu.dropped"), 0, "{context}");
    let dropped_lines = run
        .err
        .lines()
        .filter(|l| l.contains("dropped message on /rosi/telemetry/arms_joints_position"))
        .count();
    assert_eq!(dropped_lines, 2, "{context}");
    assert!(
        run.err.contains("speeds held at zero: telemetry is"),
        "{context}"
    );
    check_stamps(&bag, &run, &context).unwrap_or_else(|e| panic!("{e}\n{context}"));
}

/// How long before its publication the peer stamps each IMU message (its sample time), s:
/// well within the controller's 0.1 s staleness limit with the 40 Hz telemetry's period.
const IMU_AGE_S: f64 = 0.04;

/// The bus stamps of the interop run's bag (`rosi_driver::stamp`): the IMU, stamped
/// [`IMU_AGE_S`] before its publication, lies that much before the flipper positions
/// published with it (stamped at reception, it had lain with them); the track speeds, whose
/// stamps are 0, are stamped at reception, and the log says which topic is stamped how.
fn check_stamps(
    bag: &Path,
    run: &Finished,
    context: &str,
) -> Result<(), Box<dyn std::error::Error>> {
    let bag = Bag::open(bag)?;
    let (mut joints, mut imu) = (Vec::new(), Vec::new());
    for msg in bag.messages() {
        let msg = msg?;
        if msg.is::<JointState>() {
            joints.push(msg.decode::<JointState>()?.header.stamp_ns as i64);
        } else if msg.is::<Imu>() {
            imu.push(msg.decode::<Imu>()?.header.stamp_ns as i64);
        }
    }
    assert!(joints.len() >= 20 && imu.len() >= 20, "{context}");
    let age_ns = (IMU_AGE_S * 1e9) as i64;
    // Each IMU stamp's offset to the flipper positions' stamp nearest its publication.
    let offsets: Vec<i64> = imu
        .iter()
        .filter_map(|&s| {
            let published = s + age_ns;
            let nearest = joints.iter().min_by_key(|&&j| (j - published).abs())?;
            Some(nearest - s)
        })
        .collect();
    // The two stamps of a pair come from one header: they differ by the age to within the
    // two readings of the clocks (microseconds); the telemetry's period is 25 ms.
    let worst = offsets
        .iter()
        .map(|&d| (d - age_ns).abs())
        .max()
        .unwrap_or(0);
    assert!(
        worst < 1_000_000,
        "IMU stamps before their flipper positions' by {:?} ms, not {} ms\n{context}",
        offsets.iter().map(|&d| d as f64 * 1e-6).collect::<Vec<_>>(),
        IMU_AGE_S * 1e3
    );
    eprintln!(
        "{} IMU stamps {IMU_AGE_S} s before their flipper positions' to within {:.3} ms",
        offsets.len(),
        worst as f64 * 1e-6
    );
    for line in [
        "/rosi/sensors/imu: stamped by its headers",
        "/rosi/telemetry/arms_joints_position: stamped by its headers",
        "/rosi/telemetry/traction_joints_velocity: stamped at reception",
    ] {
        assert!(run.err.contains(line), "no log line {line:?}\n{context}");
    }
    assert!(run.out.contains(" imu.late=0 "), "{context}");
    Ok(())
}

/// A robot whose IMU's clock is 0.3 s behind this machine's (not synchronised, but within the
/// second of `rosi_driver::stamp`): under the profile's `[stamps] source = "auto"` every IMU
/// sample is 0.3 s old on arrival, the controller holds the robot for stale telemetry (no
/// non-zero command within the peer's wait), and the log says why and what to do; with
/// `source = "reception"` the same robot gets its commands.
#[test]
fn a_robot_clock_behind_this_one_holds_the_robot_until_the_profile_stamps_at_reception() {
    let Some(python) = require(peer_python()) else {
        return;
    };
    let Some(ns) = require(NetNs::create("cli-clock").map_err(|e| e.to_string())) else {
        return;
    };
    let domain = 46;
    let scratch = Scratch::new("clock", domain);
    for (source, moves) in [("auto", false), ("reception", true)] {
        let profile = scratch.0.join(format!("{source}.toml"));
        let text =
            test_profile(domain).replace("source = \"auto\"", &format!("source = \"{source}\""));
        std::fs::write(&profile, text).expect("profile");
        let run = rosi_cli_run(&ns, &profile, &["--preset", "step", "--speed", "0.1"]);
        let peer = robot_peer(
            &ns,
            &python,
            domain,
            &[
                "--imu-age",
                "0.3",
                "--discovery-timeout",
                "8",
                "--alive",
                "0.4",
            ],
        );
        let (run, context) = stop_run(run, &peer.context("peer"));
        let context = format!("source = {source:?}\n{context}");
        assert_eq!(peer.ok, moves, "{context}");
        // The first sample 0.3 s old and then the time it took to arrive.
        let warned = run.err.lines().any(|l| {
            let age_ms = l
                .split_once("/rosi/sensors/imu: its first message was ")
                .and_then(|(_, rest)| rest.split_once(" ms old on arrival, more than the 100 ms"))
                .and_then(|(age, _)| age.parse::<f64>().ok());
            age_ms.is_some_and(|age| (300.0..400.0).contains(&age))
                && l.contains("[stamps] source = \"reception\"")
        });
        assert_eq!(warned, !moves, "{context}");
        if !moves {
            assert!(peer.out.contains("no non-zero commands"), "{context}");
            assert!(
                run.err
                    .contains("controller holds the robot: telemetry is stale"),
                "{context}"
            );
        }
    }
}

/// The end-to-end case: scenario, its `rosi-cli run` preset (the table chosen from the 2D
/// laser's scans over DDS), and the thesis' speed, m/s.
const E2E_SCENARIO: (&str, ScenarioKind, &str) = ("rail", ScenarioKind::Rail, "auto");
const E2E_SPEED: f64 = rosi_cli::sim::run::RAIL_SPEED;

#[derive(Debug, Deserialize)]
struct SimReport {
    success: bool,
    failures: Vec<String>,
    time_to_clear_s: Option<f64>,
}

#[test]
fn sim_behind_ros2_with_rosi_cli_run_clears_the_obstacle_as_the_lock_step_run_does() {
    let Some(ns) = require(NetNs::create("cli-e2e").map_err(|e| e.to_string())) else {
        return;
    };
    let domain = 45;
    let scratch = Scratch::new("e2e", domain);
    let (scenario, kind, preset) = E2E_SCENARIO;
    let speed = E2E_SPEED.to_string();
    let wall = Instant::now();
    let bag = scratch.0.join("run.mcap");
    let bag_arg = bag.to_string_lossy();
    let run = rosi_cli_run(
        &ns,
        &scratch.profile(),
        &["--preset", preset, "--speed", &speed, "--record", &bag_arg],
    );
    let mut sim = ns.command(ROSI_CLI);
    sim.args([
        "sim",
        "--ros2",
        "--json",
        "--scenario",
        scenario,
        "--speed",
        &speed,
    ])
    .arg("--profile")
    .arg(scratch.profile());
    let sim = finish(
        Guarded::spawn(sim, "rosi-cli sim --ros2"),
        Duration::from_secs(120),
    );
    let (run, context) = stop_run(run, &sim.context("sim"));
    let over_dds: SimReport = serde_json::from_str(sim.out.trim())
        .unwrap_or_else(|e| panic!("no report: {e}\n{context}"));
    eprintln!(
        "over DDS: {over_dds:?}, wall {:.1} s",
        wall.elapsed().as_secs_f64()
    );
    assert!(over_dds.success, "{:?}\n{context}", over_dds.failures);
    assert!(sim.ok, "exit status of a successful run\n{context}");
    if let Err(e) = check_run_bag(&bag, &run.out, &context) {
        panic!("{}: {e}\n{context}", bag.display());
    }
    // The controller chose the rail's table from the scans the robot published.
    let tables: Vec<&str> = run
        .out
        .lines()
        .filter(|l| l.starts_with("sequence table: "))
        .collect();
    assert!(
        tables
            .first()
            .is_some_and(|l| l.contains("rail at") && l.contains("(rail 0.1")),
        "{tables:?}\n{context}"
    );

    // The same run in lock-step: the same criteria hold, clearing at about the same time.
    let lock_step = rosi_cli::sim::run(
        &RunConfig {
            speed: Some(E2E_SPEED),
            config: Some(rosi_cli::live::Preset::Auto.config()),
            ..RunConfig::new(kind, ControllerKind::Pfc)
        },
        &mut |_| {},
    )
    .expect("the lock-step run");
    let report = &lock_step.report;
    assert!(report.success, "lock-step: {:?}", report.failures);
    let (a, b) = (
        over_dds.time_to_clear_s.expect("cleared"),
        report.time_to_clear_s.expect("cleared"),
    );
    eprintln!("time to clear: {a:.2} s over DDS, {b:.2} s in lock-step");
    assert!((a - b).abs() < 3.0, "{a} s over DDS, {b} s in lock-step");
}

/// The bag of `rosi-cli run --record` stopped by SIGINT (`out` its stdout): finished (it
/// opens without recovery), nothing lost, telemetry, commands and status in it, the last
/// commands the controller's zero speeds; and `rosi-cli replay` runs the controller on it
/// (free-running is not deterministic: no comparison). Errors of the bag or the replay are
/// returned for the caller to report with its context.
fn check_run_bag(path: &Path, out: &str, context: &str) -> Result<(), Box<dyn std::error::Error>> {
    let summary = out.lines().find(|l| l.starts_with("recorded "));
    assert!(
        summary.is_some_and(|s| s.ends_with("(0 lost)")),
        "recording summary {summary:?}\n{context}"
    );
    let bag = Bag::open(path)?;
    let info = bag.info()?;
    eprint!("{info}");
    for topic in [
        JointState::ROS_TOPIC,
        Imu::ROS_TOPIC,
        LaserScan::ROS_TOPIC,
        FlipperCommand::ROS_TOPIC,
        TractionCommand::ROS_TOPIC,
        ControllerStatus::ROS_TOPIC,
    ] {
        let count = info.topic(topic).map_or(0, |t| t.count);
        assert!(count > 0, "{topic}: {count} messages\n{info}\n{context}");
    }
    let (mut flipper, mut traction) = (None, None);
    for msg in bag.messages() {
        let msg = msg?;
        if msg.is::<FlipperCommand>() {
            flipper = Some(msg.decode::<FlipperCommand>()?.speed);
        } else if msg.is::<TractionCommand>() {
            traction = Some(msg.decode::<TractionCommand>()?.speed);
        }
    }
    assert_eq!(flipper, Some([0.0; 4]), "last flipper command\n{context}");
    assert_eq!(traction, Some([0.0; 4]), "last traction command\n{context}");
    // The controller went through the whole sequence and back to A: its distances grew from
    // the wheel angles the bridge integrates (with angles of 0 it stayed in C for good).
    let timeline = rosi_cli::bag_states::state_timeline(&bag)?;
    let states: Vec<String> = timeline
        .changes
        .iter()
        .map(|c| c.state.map_or_else(|e| e.to_string(), |s| format!("{s:?}")))
        .collect();
    assert_eq!(states, ["A", "B", "C", "D", "A"], "{timeline}\n{context}");

    let report = replay(&ReplayOptions::fast(path))?;
    eprint!("{report}");
    assert!(report.ticks > 100, "{report}");
    for topic in [JointState::ROS_TOPIC, Imu::ROS_TOPIC] {
        assert_eq!(
            report.published.get(topic).copied(),
            info.topic(topic).map(|t| t.count),
            "{topic}"
        );
    }
    Ok(())
}
