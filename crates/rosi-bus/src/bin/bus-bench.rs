//! Round-trip latency of the bus: publisher -> subscriber -> reply, for a `JointState` and for
//! a full `PointCloud` (written and read in place in shared memory, never copied), and the
//! duration of a lock-step tick with one participant (always event-driven).
//!
//! ```sh
//! cargo run --release -p rosi-bus --bin bus-bench -- [--round-trips N] [--wait event|spin]
//! ```
//!
//! The process spawns itself as the echo peer. `--wait event` (the default) blocks both sides
//! on iceoryx2 listeners (no polling, `Subscriber::wait`); `--wait spin` busy-polls
//! `Subscriber::receive`, which trades two fully used cores for the lowest latency (bench only;
//! on a loaded machine a spinning side can also delay its peer).

use rosi_bus::{
    Bus, BusError, ClockOwner, ClockParticipant, CloudPoint, Header, JointState, Message,
    POINT_CLOUD_CAPACITY, PointCloud, Received, Subscriber, unique_prefix,
};
use std::io::{BufRead, BufReader};
use std::process::{Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

const TIMEOUT: Duration = Duration::from_secs(10);
const WARM_UP: usize = 1_000;

/// How a side waits for the next message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Wait {
    Event,
    Spin,
}

impl Wait {
    fn parse(s: &str) -> Result<Self, String> {
        match s {
            "event" => Ok(Self::Event),
            "spin" => Ok(Self::Spin),
            _ => Err(format!("--wait takes event or spin, not {s:?}")),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::Event => "event",
            Self::Spin => "spin",
        }
    }

    /// The next message of `subscriber`.
    fn next<T: Message>(self, subscriber: &mut Subscriber<T>) -> Result<Received<T>, BusError> {
        let start = Instant::now();
        loop {
            let received = match self {
                Self::Event => subscriber.wait(TIMEOUT)?,
                Self::Spin => subscriber.receive()?,
            };
            if let Some(message) = received {
                return Ok(message);
            }
            if start.elapsed() > TIMEOUT {
                return Err(BusError::Timeout {
                    what: subscriber.service().to_owned(),
                    timeout: TIMEOUT,
                });
            }
            std::hint::spin_loop();
        }
    }
}

fn main() -> ExitCode {
    match run(std::env::args().skip(1).collect()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bus-bench: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: Vec<String>) -> Result<(), String> {
    let mut round_trips = 100_000;
    let mut wait = Wait::Event;
    let mut echo_prefix = None;
    let mut args = args.into_iter();
    while let Some(arg) = args.next() {
        let mut value = || args.next().ok_or(format!("{arg} needs a value"));
        match arg.as_str() {
            "--round-trips" => {
                round_trips = value()?
                    .parse()
                    .map_err(|e| format!("--round-trips: {e}"))?
            }
            "--wait" => wait = Wait::parse(&value()?)?,
            "--echo" => echo_prefix = Some(value()?),
            _ => return Err(format!("unknown argument {arg}")),
        }
    }
    match echo_prefix {
        Some(prefix) => echo(&prefix, wait, WARM_UP + round_trips).map_err(|e| e.to_string()),
        None => measure(wait, round_trips),
    }
}

/// Small messages go out on `ping_small`, clouds on `ping_cloud`; both are answered with a
/// `JointState` on `pong`.
fn echo(prefix: &str, wait: Wait, rounds: usize) -> Result<(), BusError> {
    let bus = Bus::open(prefix, "bench-echo")?;
    let mut small = bus.subscriber_on::<JointState>("ping_small")?;
    let mut clouds = bus.subscriber_on::<PointCloud>("ping_cloud")?;
    let mut pong = bus.publisher_on::<JointState>("pong")?;
    pong.wait_for_subscribers(1, TIMEOUT)?;
    println!("ready");
    for _ in 0..rounds {
        let ping = wait.next(&mut small)?;
        pong.publish(&ping)?;
    }
    for _ in 0..rounds {
        let cloud = wait.next(&mut clouds)?;
        let mut reply = pong.loan()?;
        *reply = JointState::default();
        reply.header.stamp_ns = cloud.header.stamp_ns;
        // Read the cloud in place: its size and last point go back in the reply.
        reply.wheels.position[0] = cloud.len() as f64;
        reply.wheels.position[1] = cloud.points().last().map_or(0.0, |p| p.position[0].into());
        drop(cloud);
        reply.send()?;
    }
    // The lock-step clock: the owner ticks, this participant acknowledges.
    let mut clock = ClockParticipant::join(&bus, "bench", TIMEOUT)?;
    for _ in 0..rounds {
        let tick = clock.next_tick()?;
        clock.ack(&tick)?;
    }
    // Samples of a publisher that leaves are discarded: stay until the last reply is read.
    while pong.subscriber_count() > 0 {
        std::thread::sleep(Duration::from_millis(1));
    }
    Ok(())
}

fn measure(wait: Wait, round_trips: usize) -> Result<(), String> {
    let prefix = unique_prefix("bench");
    let bus = Bus::open(&prefix, "bench").map_err(|e| e.to_string())?;
    let mut pong = bus
        .subscriber_on::<JointState>("pong")
        .map_err(|e| e.to_string())?;
    let mut small = bus
        .publisher_on::<JointState>("ping_small")
        .map_err(|e| e.to_string())?;
    let mut clouds = bus
        .publisher_on::<PointCloud>("ping_cloud")
        .map_err(|e| e.to_string())?;
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let mut child = Command::new(exe)
        .args(["--echo", &prefix, "--wait", wait.name()])
        .args(["--round-trips", &round_trips.to_string()])
        .stdout(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot spawn the echo peer: {e}"))?;
    let mut line = String::new();
    if let Some(stdout) = child.stdout.take() {
        BufReader::new(stdout)
            .read_line(&mut line)
            .map_err(|e| e.to_string())?;
    }
    if line.trim() != "ready" {
        return Err("the echo peer did not start".to_owned());
    }
    small
        .wait_for_subscribers(1, TIMEOUT)
        .and_then(|()| clouds.wait_for_subscribers(1, TIMEOUT))
        .map_err(|e| e.to_string())?;

    println!(
        "rosi-bus round trip (publisher -> subscriber -> reply), wait = {}, {round_trips} round trips after {WARM_UP} warm-up",
        wait.name()
    );
    let small_times = rounds(round_trips, |i| {
        let mut ping = small.loan()?;
        *ping = JointState::default();
        ping.header = Header::at(i);
        ping.flippers.position = [i as f64; 4];
        ping.send()?;
        check_reply(wait.next(&mut pong)?, i, |r| {
            r.flippers.position[3] == i as f64
        })
    })
    .map_err(|e| e.to_string())?;
    report(
        &format!("JointState ({} B)", size_of::<JointState>()),
        small_times,
    );

    let cloud_service = clouds.service().to_owned();
    let cloud_times = rounds(round_trips, |i| {
        let mut cloud = clouds.loan()?;
        cloud.header = Header::at(i);
        cloud
            .set_len(POINT_CLOUD_CAPACITY)
            .map_err(|source| BusError::Capacity {
                service: cloud_service.clone(),
                source,
            })?;
        let marker = CloudPoint {
            position: [i as f32, 0.0, 0.0],
            ..CloudPoint::default()
        };
        let points = cloud.points_mut();
        points[0] = marker;
        points[POINT_CLOUD_CAPACITY - 1] = marker;
        cloud.send()?;
        check_reply(wait.next(&mut pong)?, i, |r| {
            r.wheels.position[0] == POINT_CLOUD_CAPACITY as f64
                && r.wheels.position[1] == f64::from(i as f32)
        })
    })
    .map_err(|e| e.to_string())?;
    report(
        &format!(
            "PointCloud, {POINT_CLOUD_CAPACITY} points ({} B)",
            size_of::<PointCloud>()
        ),
        cloud_times,
    );
    let mut clock = ClockOwner::lock_step(&bus, &["bench"], 1_000_000, TIMEOUT)
        .and_then(|mut clock| clock.wait_for_participants().map(|()| clock))
        .map_err(|e| e.to_string())?;
    let tick_times = rounds(round_trips, |_| clock.tick().map(drop)).map_err(|e| e.to_string())?;
    report("lock-step tick (Clock -> ack)", tick_times);
    drop(pong);
    let status = child.wait().map_err(|e| e.to_string())?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("the echo peer failed: {status}"))
    }
}

/// Runs `WARM_UP + n` round trips of `round_trip(i)` and returns the last `n` durations, ns.
fn rounds(
    n: usize,
    mut round_trip: impl FnMut(u64) -> Result<(), BusError>,
) -> Result<Vec<u64>, BusError> {
    let mut times = Vec::with_capacity(n);
    for i in 0..(WARM_UP + n) as u64 {
        let start = Instant::now();
        round_trip(i)?;
        let elapsed = start.elapsed().as_nanos() as u64;
        if i >= WARM_UP as u64 {
            times.push(elapsed);
        }
    }
    Ok(times)
}

fn check_reply(
    reply: Received<JointState>,
    i: u64,
    ok: impl Fn(&JointState) -> bool,
) -> Result<(), BusError> {
    if reply.header.stamp_ns == i && ok(&reply) {
        Ok(())
    } else {
        Err(BusError::Protocol(format!(
            "round trip {i}: unexpected reply {:?}",
            *reply
        )))
    }
}

fn report(what: &str, mut times: Vec<u64>) {
    times.sort_unstable();
    let at = |q: f64| times[((times.len() - 1) as f64 * q).round() as usize] as f64 / 1e3;
    println!(
        "{what:<34} median {:>7.2} us   p99 {:>7.2} us   max {:>9.2} us",
        at(0.5),
        at(0.99),
        at(1.0)
    );
}
