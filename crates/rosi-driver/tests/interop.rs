//! Interop with a real DDS implementation: a Cyclone DDS participant (python `cyclonedds`)
//! plays the robot, the crate's `rosi-driver-demo` (the bridge with a fixed command source)
//! answers. Everything runs inside a network namespace the test creates and deletes.
//!
//! Skips with a reason when the peer (python with cyclonedds, see `ci/install-peers.sh`) or
//! the rights to create a namespace are missing, unless `ROSI_REQUIRE_PEERS=1`.

use rosi_driver::netns::NetNs;
use rosi_driver::profile::ROSI_PROFILE_TOML;
use serde::Deserialize;
use std::io::Read;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The python with cyclonedds: `$ROSI_PEER_PYTHON`, else the venv of `ci/install-peers.sh`.
fn peer_python() -> Result<PathBuf, String> {
    let python = match std::env::var_os("ROSI_PEER_PYTHON") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(
            std::env::var_os("ROSI_PEER_VENV").unwrap_or_else(|| "/tmp/rosi-peers-venv".into()),
        )
        .join("bin/python"),
    };
    let ok = Command::new(&python)
        .args(["-c", "import cyclonedds.domain"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if ok {
        Ok(python)
    } else {
        Err(format!(
            "no python with cyclonedds at {} (run crates/rosi-driver/ci/install-peers.sh)",
            python.display()
        ))
    }
}

/// Skips (returns `None`) with a one-line reason, or fails under `ROSI_REQUIRE_PEERS=1`.
fn require<T>(peer: Result<T, String>) -> Option<T> {
    match peer {
        Ok(v) => Some(v),
        Err(reason) => {
            let required = std::env::var("ROSI_REQUIRE_PEERS").as_deref() == Ok("1");
            assert!(
                !required,
                "peer required (ROSI_REQUIRE_PEERS=1) but missing: {reason}"
            );
            eprintln!("skipped: {reason}");
            None
        }
    }
}

/// A child process killed when dropped (so a failing test leaves nothing running).
struct Guarded(Child);

impl Drop for Guarded {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Waits for the child, killing it after `timeout`; returns (success, stdout, stderr).
fn finish(mut child: Guarded, timeout: Duration) -> (bool, String, String) {
    let start = Instant::now();
    let status = loop {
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
    (status, out, err)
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

#[test]
fn cyclone_dds_robot_gets_typed_signed_commands_and_zeros_when_silent() {
    let Some(python) = require(peer_python()) else {
        return;
    };
    let Some(ns) = require(NetNs::create("interop").map_err(|e| e.to_string())) else {
        return;
    };
    let domain = 41;
    let dir = std::env::temp_dir().join(format!("rosi-driver-interop-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let profile = dir.join("profile.toml");
    std::fs::write(&profile, test_profile(domain)).unwrap();
    // Cyclone DDS on the namespace's loopback, multicast enabled.
    let cyclone = "<CycloneDDS><Domain><General><Interfaces>\
        <NetworkInterface name=\"lo\" multicast=\"true\"/></Interfaces></General></Domain></CycloneDDS>";

    let (flipper_speed, wheel_speed) = (0.2, 2.0);
    let driver = Guarded(
        ns.command(env!("CARGO_BIN_EXE_rosi-driver-demo"))
            .arg("--profile")
            .arg(&profile)
            .args(["--flipper-speed", &flipper_speed.to_string()])
            .args(["--wheel-speed", &wheel_speed.to_string()])
            .args(["--duration", "60"])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start rosi-driver-demo"),
    );
    // Raw angles of nodes 1..4: 120 deg (project 30 deg) but node 4 at its upper limit (raw
    // 160 deg, project 70 deg), where a positive speed would drive it past the limit. Node 2
    // (sign -1, offset 45 deg) at raw 0 deg is at project 45 deg.
    let angles = [120f64, 0.0, 120.0, 160.0].map(f64::to_radians);
    let angles = angles.map(|a| a.to_string()).join(",");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peers/robot_peer.py");
    let peer = Guarded(
        ns.command(&python)
            .arg(script)
            .args(["--domain", &domain.to_string(), "--angles", &angles])
            .env("CYCLONEDDS_URI", cyclone)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start the cyclonedds peer"),
    );
    let (peer_ok, peer_out, peer_err) = finish(peer, Duration::from_secs(60));
    let mut driver = driver;
    drop(driver.0.stdin.take()); // ends the demo
    let (driver_ok, driver_out, driver_err) = finish(driver, Duration::from_secs(15));
    let context = format!(
        "peer stdout:\n{peer_out}\npeer stderr:\n{peer_err}\ndriver stdout:\n{driver_out}\ndriver stderr:\n{driver_err}"
    );
    assert!(peer_ok, "the peer failed\n{context}");
    assert!(driver_ok, "the driver failed\n{context}");
    let report: PeerReport =
        serde_json::from_str(peer_out.trim()).unwrap_or_else(|e| panic!("{e}\n{context}"));

    // Correctly typed (Cyclone decoded them as rosi_interfaces RosiJointArray) and signed:
    // raw = sign * project speed, node 4's flipper held by its angle limit.
    let expected_arms = [
        (1, flipper_speed),
        (2, -flipper_speed),
        (3, flipper_speed),
        (4, 0.0),
    ];
    let expected_traction = [
        (1, wheel_speed),
        (2, wheel_speed),
        (3, -wheel_speed),
        (4, -wheel_speed),
    ];
    assert!(report.arms.alive_count >= 20, "{context}");
    assert!(report.traction.alive_count >= 20, "{context}");
    for cmd in &report.arms.alive {
        assert_eq!(cmd.as_slice(), expected_arms, "{context}");
    }
    for cmd in &report.traction.alive {
        assert_eq!(cmd.as_slice(), expected_traction, "{context}");
    }

    // Silence: the first zero within 100 ms of the first missed telemetry (one period after
    // the last), not before the watchdog's 100 ms, and nothing but zeros afterwards.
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
        assert!(at >= 95.0, "{name}: zero too early, at {at} ms\n{context}");
        assert!(
            stream.after_silence[first_zero..]
                .iter()
                .all(|&(_, nonzero)| !nonzero),
            "{name}: non-zero after the stop\n{context}"
        );
        eprintln!("{name} commands zero {at:.1} ms after the last telemetry");
    }

    // The bad messages: counted, dropped, logged naming the topic; the IMU went through.
    let stats = driver_out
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
    assert!(value("limited_commands") >= 20, "{context}");
    let dropped_lines = driver_err
        .lines()
        .filter(|l| l.contains("dropped message on /rosi/telemetry/arms_joints_position"))
        .count();
    assert_eq!(dropped_lines, 2, "{context}");
    assert!(
        driver_err.contains("speeds held at zero: telemetry is"),
        "{context}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
