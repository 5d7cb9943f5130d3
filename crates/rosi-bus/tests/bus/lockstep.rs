//! Lock-step runs are deterministic under CPU load, a run after `kill -9` of a previous one
//! works, a participant that dies is reported, one stopped and continued carries on, a
//! silent one is timed out naming the tick, and an owner gone before its first tick is
//! reported gone.

use crate::peer::Peer;
use crate::scenario;
use rosi_bus::{Bus, BusError, Clock, ClockOwner, ClockParticipant, unique_prefix};
use std::time::{Duration, Instant};

const TICKS: u64 = 300;

/// The trajectory the scenario must produce: the same law and step, without any bus.
fn reference() -> Vec<[f64; 4]> {
    let mut position = [0.0; 4];
    (0..TICKS)
        .map(|_| {
            position = scenario::step(position, scenario::flipper_speed(position));
            position
        })
        .collect()
}

/// One lock-step run against a controller process under a fresh prefix.
fn run(prefix: &str) -> Vec<[f64; 4]> {
    let controller = Peer::start(&["controller", prefix]);
    let trajectory = scenario::simulate(prefix, TICKS, |_| {}).unwrap();
    // The controller leaves when the clock owner has gone.
    let (ok, err) = controller.finish();
    assert!(ok, "controller failed: {err}");
    trajectory
}

#[test]
fn lock_step_is_deterministic_under_cpu_load() {
    let _load = Peer::start(&["burn", "60"]);
    // Two runs at once (different prefixes), competing with the load and with each other.
    let runs: Vec<_> = (0..2)
        .map(|_| {
            let prefix = unique_prefix("lockstep");
            std::thread::spawn(move || run(&prefix))
        })
        .collect();
    let expected = reference();
    for handle in runs {
        let trajectory = handle.join().unwrap();
        // Bitwise equal: not a step lost, repeated or taken with a stale command.
        assert_eq!(trajectory, expected);
    }
    // The loop really moved toward its equilibrium.
    assert!(expected[0] != expected[TICKS as usize - 1]);
}

#[test]
fn a_run_after_kill_9_of_the_previous_run_works() {
    let prefix = unique_prefix("killed");
    let mut sim = Peer::start(&["sim", &prefix]);
    let controller = Peer::start(&["controller", &prefix]);
    sim.expect_line("running");
    sim.kill_9();
    controller.kill_9();
    // Same prefix, same services: the dead run's resources are removed on start-up.
    assert_eq!(run(&prefix), reference());
}

#[test]
fn a_participant_that_dies_is_reported() {
    let prefix = unique_prefix("dies");
    let mut controller = Some(Peer::start(&["controller", &prefix]));
    let result = scenario::simulate(&prefix, TICKS, |tick| {
        if tick == 5
            && let Some(peer) = controller.take()
        {
            peer.kill_9();
        }
    });
    match result {
        Err(BusError::Gone { what }) => assert!(what.contains(scenario::CONTROLLER), "{what}"),
        other => panic!("expected the dead participant to be reported, got {other:?}"),
    }
}

#[test]
fn a_participant_stopped_and_continued_while_it_waits_carries_on() {
    let prefix = unique_prefix("stopped");
    let controller = Peer::start(&["controller", &prefix]);
    // After tick 5 the controller has answered and waits for tick 6: SIGCONT interrupts that
    // wait (EINTR), which used to end it with "cannot receive ...: InterruptSignal".
    let trajectory = scenario::simulate(&prefix, TICKS, |tick| {
        if tick == 5 {
            controller.signal("STOP");
            std::thread::sleep(Duration::from_millis(100));
            controller.signal("CONT");
        }
    });
    assert_eq!(trajectory.unwrap(), reference());
    let (ok, err) = controller.finish();
    assert!(ok, "controller failed: {err}");
}

#[test]
fn a_free_running_clock_follows_the_wall_clock() {
    let bus = Bus::open(&unique_prefix("free"), "test").unwrap();
    let mut ticks = bus.subscriber::<Clock>().unwrap();
    let step = Duration::from_millis(5);
    let mut clock = ClockOwner::free_running(&bus, step.as_nanos() as u64).unwrap();
    let start = Instant::now();
    for k in 0..4 {
        let sent = clock.tick().unwrap();
        let received = ticks.receive().unwrap().expect("the tick");
        assert_eq!((sent.tick, received.tick), (k, k));
        assert_eq!(received.header.stamp_ns, k * step.as_nanos() as u64);
    }
    // Tick k is not sent before k steps of wall-clock time.
    assert!(start.elapsed() >= 3 * step);
}

#[test]
fn ticking_before_the_participants_joined_is_an_error() {
    let bus = Bus::open(&unique_prefix("early"), "test").unwrap();
    let mut clock = ClockOwner::lock_step(&bus, &["late"], 1, Duration::from_secs(1)).unwrap();
    match clock.tick() {
        Err(BusError::Protocol(reason)) => assert!(reason.contains("late"), "{reason}"),
        other => panic!("expected a protocol error, got {other:?}"),
    }
}

/// A lock-step owner (waiting `timeout` for its participant) on a fresh prefix of `tag`, its
/// bus, and the participant `name` joined with `participant_timeout` in a thread of its own
/// that runs `body` on its clock.
fn owner_and_participant<R: Send + 'static>(
    tag: &str,
    name: &'static str,
    timeout: Duration,
    participant_timeout: Duration,
    body: impl FnOnce(ClockParticipant) -> R + Send + 'static,
) -> (Bus, ClockOwner, std::thread::JoinHandle<R>) {
    let prefix = unique_prefix(tag);
    let owner_bus = Bus::open(&prefix, "owner").unwrap();
    let owner = ClockOwner::lock_step(&owner_bus, &[name], 1, timeout).unwrap();
    let participant = std::thread::spawn(move || {
        let bus = Bus::open(&prefix, name).unwrap();
        body(ClockParticipant::join(&bus, name, participant_timeout).unwrap())
    });
    (owner_bus, owner, participant)
}

#[test]
fn an_owner_gone_before_its_first_tick_is_reported_gone() {
    // A replay that fails on its bag before the first tick drops its clock while its bus
    // node lives on: the participant had waited out its timeout (10 s in a replay), as it had
    // never seen the clock while waiting.
    let timeout = Duration::from_secs(30);
    let (_bus, mut owner, participant) =
        owner_and_participant("gone-early", "early", timeout, timeout, |mut clock| {
            let start = Instant::now();
            (clock.next_tick().map(|c| c.tick), start.elapsed())
        });
    owner.wait_for_participants().unwrap();
    drop(owner);
    let (result, waited) = participant.join().unwrap();
    match result {
        Err(BusError::Gone { what }) => assert!(what.contains("clock owner"), "{what}"),
        other => panic!("expected the owner gone, got {other:?} after {waited:?}"),
    }
}

#[test]
fn a_silent_peer_is_timed_out_naming_the_tick_awaited() {
    let timeout = Duration::from_millis(200);
    // The participant answers tick 0, receives tick 1 without answering it, then waits for
    // tick 2, which the owner (still there, timing out on tick 1) never sends. It waits
    // longer than the owner, so that the owner times out on it and does not see it leave.
    let (_bus, mut owner, participant) =
        owner_and_participant("silent", "quiet", timeout, 3 * timeout, |mut clock| {
            let first = clock.next_tick().unwrap();
            clock.ack(&first).unwrap();
            let second = clock.next_tick().unwrap();
            ((first.tick, second.tick), clock.next_tick().map(|c| c.tick))
        });
    owner.wait_for_participants().unwrap();
    assert_eq!(owner.tick().unwrap().tick, 0);
    let owner_result = owner.tick();
    let (received, participant_result) = participant.join().unwrap();
    assert_eq!(received, (0, 1));
    match owner_result {
        Err(BusError::Timeout { what, .. }) => {
            assert!(what.contains("quiet") && what.contains("tick 1"), "{what}");
        }
        other => panic!("expected the owner to time out, got {other:?}"),
    }
    match participant_result {
        Err(BusError::Timeout { what, .. }) => {
            assert!(what.contains("quiet") && what.contains("tick 2"), "{what}");
        }
        other => panic!("expected the participant to time out, got {other:?}"),
    }
}
