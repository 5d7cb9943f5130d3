//! The `rosi-cli sim` command line: JSON on stdout, exit status by success.

use std::process::Command;

#[path = "../../../tests/support/signal.rs"]
mod signal;

fn rosi_cli(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rosi-cli"))
        .args(args)
        .output()
        .expect("rosi-cli runs")
}

/// A fresh folder of this test process, `rosi-cli-TAG-PID` in the system's temp folder.
fn temp_dir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rosi-cli-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

#[test]
fn a_failed_run_prints_its_reasons_and_exits_with_status_1() {
    // Higher than the chassis bottom at the rail table's full lift (0.33 m).
    let out = rosi_cli(&["sim", "--scenario", "rail", "--height", "0.36", "--json"]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let stdout = String::from_utf8(out.stdout).expect("UTF-8");
    assert_eq!(stdout.lines().count(), 1, "one JSON object: {stdout}");
    assert!(
        stdout.starts_with('{') && stdout.contains("\"success\":false"),
        "{stdout}"
    );
    assert!(stdout.contains("\"failures\":[\""), "{stdout}");
}

#[test]
fn a_successful_run_exits_with_status_0() {
    let out = rosi_cli(&["sim", "--scenario", "flat", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("\"success\":true"));
}

#[test]
fn the_flipper_drive_is_chosen_on_the_command_line_and_reported() {
    let json = |args: &[&str]| {
        let out = rosi_cli(&[&["sim", "--scenario", "flat", "--json"], args].concat());
        assert_eq!(out.status.code(), Some(0), "{out:?}");
        String::from_utf8(out.stdout).expect("UTF-8")
    };
    assert!(json(&[]).contains("\"flipper_drive\":\"servo\""));
    assert!(json(&["--flipper-drive", "motor"]).contains("\"flipper_drive\":\"motor\""));
    // The summary names the drive only when it is not the default.
    let summary = |args: &[&str]| {
        let out = rosi_cli(&[&["sim", "--scenario", "flat"], args].concat());
        String::from_utf8(out.stdout).expect("UTF-8")
    };
    assert!(summary(&["--flipper-drive", "motor"]).contains("flipper drive: motor"));
    assert!(!summary(&[]).contains("flipper drive"));
    let out = rosi_cli(&["sim", "--flipper-drive", "stiff"]);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("--flipper-drive"));
}

#[test]
fn preset_auto_reports_the_table_it_chose_and_does_not_mix_with_a_config_file() {
    let out = rosi_cli(&["sim", "--scenario", "step", "--preset", "auto"]);
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let tables = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("tables: "))
        .unwrap_or_else(|| panic!("no tables line: {stdout}"));
    assert!(
        tables.contains("step at 0.50 s (step 0.1") && tables.contains("default at"),
        "{tables}"
    );
    // A sweep tallies the first change of each run.
    let out = rosi_cli(&[
        "sim",
        "--scenario",
        "rail",
        "--preset",
        "auto",
        "--sweep",
        "3",
    ]);
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains(
            "first table of each run: step 0, high step 0, rail 3, drop 0, refused 0, none 0;"
        ),
        "{stdout}"
    );
    // How near the chassis came, where it did not touch.
    assert!(
        stdout.contains("least chassis-obstacle clearance of a success "),
        "{stdout}"
    );
    let out = rosi_cli(&["sim", "--preset", "auto", "--config", "x.toml"]);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("--config"));
}

#[test]
fn a_bad_argument_is_one_clear_message_and_status_2() {
    for (args, says) in [
        (vec!["--height=-1"], "obstacle height"),
        // A negative number is a value, not an unknown option.
        (vec!["--height", "-1"], "obstacle height (m) = -1"),
        (vec!["--friction", "-0.5"], "ground friction = -0.5"),
        (vec!["--scenario", "flat", "--height", "0.1"], "no obstacle"),
        // Refused before the run starts, not by the simulator once the wheels turn.
        (vec!["--speed", "nan"], "invalid forward speed NaN m/s"),
        (vec!["--speed", "-0.1"], "invalid forward speed -0.1 m/s"),
        (vec!["--speed", "0"], "invalid forward speed 0 m/s"),
        (vec!["--speed", "1.5"], "at most ROSI's 1 m/s"),
        (
            vec!["--speed", "0", "--sweep", "2"],
            "invalid forward speed 0 m/s",
        ),
        // A file that cannot be read is named once, after its option.
        (
            vec!["--config", "missing-controller.toml"],
            "--config: cannot read missing-controller.toml: ",
        ),
        (
            vec!["--odom-config", "missing-odometry.toml"],
            "--odom-config: cannot read missing-odometry.toml: ",
        ),
    ] {
        let out = rosi_cli(&[&["sim"], &args[..]].concat());
        assert_eq!(out.status.code(), Some(2), "{args:?}: {out:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.starts_with("rosi-cli: ") && stderr.contains(says),
            "{args:?}: {stderr}"
        );
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        if let Some(file) = args.iter().find(|a| a.ends_with(".toml")) {
            assert_eq!(stderr.matches(file).count(), 1, "{stderr}");
        }
        assert!(out.stdout.is_empty(), "{args:?}: no run: {out:?}");
    }
    // A sweep of no runs, and plots of a sweep, are refused by the argument parser.
    for args in [
        &["sim", "--sweep", "0"][..],
        &["sim", "--sweep", "2", "--out", "plots"],
    ] {
        let out = rosi_cli(args);
        assert_eq!(out.status.code(), Some(2), "{out:?}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("--sweep"));
        assert!(out.stdout.is_empty(), "{args:?}: no run: {out:?}");
    }
    assert!(!std::path::Path::new("plots").exists());
}

#[test]
fn out_writes_the_plots_and_the_trace() {
    let dir = std::env::temp_dir().join(format!("rosi-cli-out-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let dir_arg = dir.to_str().expect("a UTF-8 temp dir");
    let out = rosi_cli(&["sim", "--scenario", "flat", "--json", "--out", dir_arg]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    if out.status.code() == Some(2) && stderr.contains("no TrueType font") {
        eprintln!("skipped: no font for the plot labels on this machine ({stderr})");
        return;
    }
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    for name in ["lift.png", "control.png", "error.png", "trajectory.png"] {
        let bytes = std::fs::read(dir.join(name)).expect("the plot exists");
        assert!(bytes.starts_with(b"\x89PNG"), "{name} is a PNG");
    }
    let trace = std::fs::read_to_string(dir.join("trace.csv")).expect("the trace exists");
    // Flat ground at 0.13 m/s for 2 m: about 15 s of 0.05 s periods.
    assert!(
        trace.lines().count() > 250,
        "{} rows",
        trace.lines().count()
    );
    std::fs::remove_dir_all(&dir).expect("clean up");
}

/// `rosi-cli odom --input log --out out`, then `extra`.
fn odom_on(log: &std::path::Path, out: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "odom",
        "--input",
        log.to_str().expect("UTF-8 path"),
        "--out",
        out.to_str().expect("UTF-8 path"),
    ];
    args.extend(extra);
    rosi_cli(&args)
}

#[test]
fn odom_names_the_log_and_its_malformed_line() {
    let dir = temp_dir("odom");
    let log = dir.join("bad.clf");
    std::fs::write(
        &log,
        "# a Carmen log\nODOM 0 0 0 0 0 0 1.0 host 1.0\nFLASER 3 1.0 2.0\n",
    )
    .expect("write log");
    let odom = || odom_on(&log, &dir.join("out"), &[]);
    let out = odom();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.starts_with(&format!("rosi-cli: {}: line 3: ", log.display())),
        "{stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    // A log without any scan is named too.
    std::fs::write(&log, "# a Carmen log\nODOM 0 0 0 0 0 0 1.0 host 1.0\n").expect("write log");
    let out = odom();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        stderr.trim_end(),
        format!("rosi-cli: {}: the log holds no laser scan", log.display())
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Writes `laser-only.clf` into `dir`: three scans of a room, all logged at the zero pose, no
/// ODOM records.
fn room_log(dir: &std::path::Path) -> std::path::PathBuf {
    let log = dir.join("laser-only.clf");
    let ranges: Vec<String> = (0..180)
        .map(|i| format!("{:.3}", 2.0 + (f64::from(i) / 9.0).sin()))
        .collect();
    let scan = |t: f64| format!("FLASER 180 {} 0 0 0 0 0 0 {t} host {t}\n", ranges.join(" "));
    std::fs::write(&log, [scan(1.0), scan(1.2), scan(1.4)].concat()).expect("write log");
    log
}

/// `odom --prior` chooses the motion prior; a log without wheel odometry runs on scan matching
/// alone whatever is asked, and says so.
#[test]
fn odom_says_which_motion_prior_it_ran_on() {
    let dir = temp_dir("prior");
    let log = room_log(&dir);
    for (prior, says) in [
        (
            None,
            "constant-velocity (scan matching alone: the log has no wheel odometry",
        ),
        (Some("wheel"), "the log has no wheel odometry"),
        (
            Some("constant-velocity"),
            "constant-velocity (scan matching alone, as asked)",
        ),
    ] {
        let extra: Vec<&str> = prior.iter().flat_map(|p| ["--prior", p]).collect();
        let out = odom_on(&log, &dir.join("out"), &extra);
        assert!(out.status.success(), "{prior:?}: {out:?}");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(stdout.contains(says), "{prior:?}: {stdout}");
    }
    let out = rosi_cli(&["odom", "--input", "x.clf", "--out", "y", "--prior", "imu"]);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `odom --config` reads the parameters (a bad value named with the file), `--prior` overrides
/// the file's, and the parameters a run used are written beside its trajectory, so that they
/// run it again to the byte.
#[test]
fn odom_runs_on_a_parameter_file_and_writes_the_one_it_used() {
    let dir = temp_dir("params");
    let log = room_log(&dir);
    let config = dir.join("odom2d.toml");
    let odom = |config: &std::path::Path, out: &str, extra: &[&str]| {
        let mut args = vec!["--config", config.to_str().expect("UTF-8 path")];
        args.extend(extra);
        odom_on(&log, &dir.join(out), &args)
    };
    std::fs::write(&config, "max_speed = 0.0\n").expect("write config");
    let out = odom(&config, "bad", &[]);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.starts_with(&format!("rosi-cli: --config {}: ", config.display()))
            && stderr.contains("`max_speed` = 0: must be positive"),
        "{stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(!dir.join("bad").exists(), "no run, no output");
    // A file that cannot be read is named once.
    let missing = dir.join("missing.toml");
    let out = odom(&missing, "bad", &[]);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.matches("missing.toml").count(), 1, "{stderr}");

    let text = "prior = \"wheel-odometry\"\nkeyframes = 4\n[icp]\nkernel_scale = 0.03\n";
    std::fs::write(&config, text).expect("write config");
    let out = odom(&config, "first", &["--prior", "constant-velocity"]);
    assert!(out.status.success(), "{out:?}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("scan matching alone, as asked"), "{stdout}");
    let used = dir.join("first").join("parameters.toml");
    assert!(
        stdout.contains(&format!("parameters     {}", used.display())),
        "{stdout}"
    );
    let written = std::fs::read_to_string(&used).expect("parameters written");
    for line in [
        "prior = \"constant-velocity\"",
        "keyframes = 4",
        "kernel_scale = 0.03",
    ] {
        assert!(written.lines().any(|l| l == line), "{line} in {written}");
    }
    let out = odom(&used, "again", &["--keep-laser-offset"]);
    assert!(out.status.success(), "{out:?}");
    let trajectory = |run: &str| {
        std::fs::read(dir.join(run).join("trajectory.tum")).expect("trajectory written")
    };
    assert_eq!(trajectory("again"), trajectory("first"));
    assert_eq!(
        std::fs::read_to_string(dir.join("again").join("parameters.toml")).expect("written"),
        written
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_closed_stdout_ends_the_process_quietly() {
    use std::os::unix::process::ExitStatusExt;
    // A pipe whose reading end is closed before rosi-cli writes: every write is EPIPE.
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_rosi-cli"))
        .arg("model")
        .stdout(writer)
        .output()
        .expect("rosi-cli runs");
    assert_eq!(out.status.signal(), Some(libc::SIGPIPE), "{out:?}");
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn an_existing_bag_a_file_for_a_folder_or_bad_parameters_are_refused() {
    let dir = temp_dir("taken");
    let path = dir.join("taken");
    std::fs::write(&path, "keep me").expect("write");
    let file = path.to_str().expect("UTF-8 path");
    // A log that reads, so that the output folder is what stops `odom`.
    let log = dir.join("one-scan.clf");
    std::fs::write(&log, "FLASER 3 1 1 1 0 0 0 0 0 0 1.0 host 1.0\n").expect("write");
    let log = log.to_str().expect("UTF-8 path");
    let under_file = format!("{file}/out");
    let imported = dir.join("imported.mcap").to_string_lossy().into_owned();
    for (args, says) in [
        (
            vec!["sim", "--scenario", "rail", "--record", file],
            "never overwritten",
        ),
        (
            vec!["sim", "--scenario", "rail", "--out", file],
            "a file, not a folder",
        ),
        (
            vec!["odom", "--input", "none.clf", "--out", file],
            "a file, not a folder",
        ),
        // A folder that cannot be made (under a file) is named, before the run.
        (
            vec!["odom", "--input", log, "--out", &under_file],
            &under_file,
        ),
        // Not TOML: the parameter file is named.
        (
            vec!["sim", "--scenario", "rail", "--odom-config", file],
            "cannot parse the odometry parameters",
        ),
        // Refused before the bag is read.
        (
            vec!["replay", file, "--rate", "inf"],
            "--rate inf must be a positive finite number",
        ),
        (vec!["replay", file, "--rate", "0"], "--rate 0 must be"),
        (
            vec!["replay", file, "--profile", file],
            &format!("profile {file}: TOML parse error"),
        ),
        (
            vec!["replay", file, "--odom-config", file],
            "cannot parse the odometry parameters",
        ),
        // Not a rosbag2 SQLite bag; and an existing output, refused before the input is read.
        (
            vec!["bag", "import", file, &imported],
            "not a rosbag2 SQLite bag: file is not a database",
        ),
        (vec!["bag", "import", "none.db3", file], "never overwritten"),
    ] {
        let out = rosi_cli(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {out:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.starts_with("rosi-cli: ") && stderr.contains(says),
            "{stderr}"
        );
        assert!(
            out.stdout.is_empty(),
            "no run: {}",
            String::from_utf8_lossy(&out.stdout)
        );
    }
    assert_eq!(std::fs::read_to_string(file).expect("read"), "keep me");
    assert!(
        !std::path::Path::new(&imported).exists(),
        "a failed import left its output"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `bag recover`: a finished bag is copied, the count of its messages said; one cut inside its
/// only chunk, as a crash leaves it, is refused in one line, and nothing is written.
#[test]
fn bag_recover_copies_a_bag_and_refuses_one_with_nothing_to_recover() {
    let dir = temp_dir("recover");
    let file = |name: &str| dir.join(name).to_str().expect("UTF-8 path").to_owned();
    let mut writer = rosi_bag::BagWriter::create(dir.join("clock.mcap")).expect("create");
    for tick in 0..2000 {
        let clock = rosi_bus::Clock {
            header: rosi_bus::Header::at(tick * 50_000_000),
            tick,
            step_ns: 50_000_000,
        };
        writer.write(&clock).expect("write");
    }
    writer.finish().expect("finish");
    let out = rosi_cli(&["bag", "recover", &file("clock.mcap"), &file("copy.mcap")]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{out:?}");
    assert!(
        stdout.contains("wrote 2000 messages on 1 topics") && stdout.contains("finished already"),
        "{stdout}"
    );
    // Cut half way through the one chunk (2000 clocks are far below a chunk's 1 MiB), found by
    // walking the records after the magic: opcode (1 byte), length (u64 LE), body.
    let bytes = std::fs::read(dir.join("clock.mcap")).expect("read");
    let mut at = 8;
    let cut = loop {
        let length = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().expect("8 bytes"));
        if bytes[at] == 0x06 {
            break at + 9 + length as usize / 2;
        }
        at += 9 + length as usize;
    };
    std::fs::write(dir.join("cut.mcap"), &bytes[..cut]).expect("write");
    let cut = rosi_bag::Bag::open_recovering(dir.join("cut.mcap")).expect("opens recovering");
    assert!(
        cut.messages().next().is_none(),
        "the cut is inside the chunk"
    );
    let out = rosi_cli(&["bag", "recover", &file("cut.mcap"), &file("fixed.mcap")]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    assert!(
        stderr.starts_with("rosi-cli: ") && stderr.contains("first chunk"),
        "{stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(!dir.join("fixed.mcap").exists(), "nothing written");
    std::fs::remove_dir_all(&dir).ok();
}

/// `bag states`: each change of the recorded state once, with its time from the bag's start,
/// an unknown code named; a bag without statuses says so; a missing bag is one message and
/// status 2.
#[test]
fn bag_states_lists_each_change_of_the_recorded_state_and_says_when_there_is_none() {
    let dir = temp_dir("states");
    let file = |name: &str| dir.join(name).to_str().expect("UTF-8 path").to_owned();
    // A status every 0.05 s from 1.0 s: A, B, an unknown code, C (codes 1, 2, 9, 3).
    let mut writer = rosi_bag::BagWriter::create(dir.join("status.mcap")).expect("create");
    for (k, code) in [1u8, 1, 1, 2, 2, 9, 3, 3].into_iter().enumerate() {
        let status = rosi_bus::ControllerStatus {
            header: rosi_bus::Header::at(1_000_000_000 + k as u64 * 50_000_000),
            state_code: code,
            ..Default::default()
        };
        writer.write(&status).expect("write");
    }
    writer.finish().expect("finish");
    let out = rosi_cli(&["bag", "states", &file("status.mcap")]);
    assert!(out.status.success(), "{out:?}");
    assert_eq!(
        String::from_utf8_lossy(&out.stdout),
        "8 statuses: A at 0.00 s, B at 0.15 s, unknown negotiation state code 9 at 0.25 s, \
         C at 0.30 s\n"
    );

    let mut writer = rosi_bag::BagWriter::create(dir.join("clock.mcap")).expect("create");
    writer.write(&rosi_bus::Clock::default()).expect("write");
    writer.finish().expect("finish");
    let out = rosi_cli(&["bag", "states", &file("clock.mcap")]);
    assert!(out.status.success(), "{out:?}");
    assert_eq!(
        String::from_utf8_lossy(&out.stdout),
        "no controller status in the bag\n"
    );

    let out = rosi_cli(&["bag", "states", &file("missing.mcap")]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    assert!(
        stderr.starts_with("rosi-cli: ") && stderr.contains("missing.mcap"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A stall of the whole process longer than the bus timeout (10 s), as when the virtual machine
/// is paused or the process gets SIGSTOP, does not end a lock-step run: it reports the same,
/// byte for byte, as without.
#[test]
fn a_run_stopped_longer_than_the_bus_timeout_carries_on() {
    let args = ["sim", "--scenario", "inspection", "--json"];
    let undisturbed = rosi_cli(&args);
    assert_eq!(undisturbed.status.code(), Some(0), "{undisturbed:?}");
    let mut child = Command::new(env!("CARGO_BIN_EXE_rosi-cli"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("rosi-cli runs");
    // The inspection run takes a few seconds: half a second in, it is setting up or running.
    std::thread::sleep(std::time::Duration::from_millis(500));
    assert!(
        child.try_wait().expect("child status").is_none(),
        "the run ended before it could be stopped"
    );
    signal::send(child.id(), "STOP");
    std::thread::sleep(std::time::Duration::from_secs(11));
    signal::send(child.id(), "CONT");
    let stopped = child.wait_with_output().expect("rosi-cli ends");
    assert_eq!(
        stopped.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&stopped.stderr)
    );
    assert_eq!(stopped.stdout, undisturbed.stdout);
}
