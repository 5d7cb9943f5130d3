//! A consumer notices a publisher that went away or fell silent; start-up after a `kill -9`
//! removes the dead process' resources.

use crate::peer::Peer;
use rosi_bus::*;
use std::time::{Duration, Instant};

const TIMEOUT: Duration = Duration::from_secs(20);

#[test]
fn a_silent_publisher_is_reported() {
    let bus = Bus::open(&unique_prefix("silent"), "test").unwrap();
    let mut subscriber = bus.subscriber::<Odometry>().unwrap();
    let silence = Duration::from_millis(50);
    assert_eq!(subscriber.liveness(silence), Liveness::NoPublisher);
    let mut publisher = bus.publisher::<Odometry>().unwrap();
    std::thread::sleep(2 * silence);
    assert!(matches!(
        subscriber.liveness(silence),
        Liveness::Silent { since } if since >= 2 * silence
    ));
    publisher.publish(&Odometry::default()).unwrap();
    assert!(subscriber.receive().unwrap().is_some());
    assert_eq!(subscriber.liveness(silence), Liveness::Alive);
    drop(publisher);
    assert_eq!(subscriber.liveness(silence), Liveness::Gone);
}

#[test]
fn a_killed_publisher_is_reported_gone() {
    let prefix = unique_prefix("gone");
    let bus = Bus::open(&prefix, "test").unwrap();
    let mut subscriber = bus.subscriber::<JointState>().unwrap();
    let peer = Peer::start(&["hold", &prefix]);
    assert!(subscriber.wait(TIMEOUT).unwrap().is_some());
    assert_eq!(subscriber.liveness(TIMEOUT), Liveness::Alive);
    peer.kill_9();
    let start = Instant::now();
    while subscriber.liveness(TIMEOUT) != Liveness::Gone {
        assert!(
            start.elapsed() < TIMEOUT,
            "the dead publisher was not noticed"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn start_up_after_kill_9_removes_stale_resources() {
    let prefix = unique_prefix("stale");
    Peer::start(&["hold", &prefix]).kill_9();
    let bus = Bus::open(&prefix, "after").unwrap();
    let mut subscriber = bus.subscriber::<JointState>().unwrap();
    // The killed process' publisher is gone, not left counted in the service.
    assert_eq!(subscriber.publisher_count(), 0);
    let mut publisher = bus.publisher::<JointState>().unwrap();
    assert_eq!(subscriber.publisher_count(), 1);
    publisher.publish(&JointState::default()).unwrap();
    assert!(subscriber.wait(TIMEOUT).unwrap().is_some());
}

#[test]
fn a_waiter_wakes_for_the_subscriber_that_has_data() {
    let bus = Bus::open(&unique_prefix("waiter"), "test").unwrap();
    let mut imu = bus.subscriber::<Imu>().unwrap();
    let mut odom = bus.subscriber::<Odometry>().unwrap();
    let mut odom_pub = bus.publisher::<Odometry>().unwrap();
    let waiter = Waiter::new().unwrap();
    let short = Duration::from_millis(30);
    assert!(waiter.wait(&[&imu, &odom], short).unwrap().is_empty());
    odom_pub.publish(&Odometry::default()).unwrap();
    assert_eq!(waiter.wait(&[&imu, &odom], TIMEOUT).unwrap(), vec![1]);
    assert!(odom.receive().unwrap().is_some());
    assert!(imu.receive().unwrap().is_none());
    // The wake-up was consumed: the next wait blocks for its full timeout.
    let start = Instant::now();
    assert!(waiter.wait(&[&imu, &odom], short).unwrap().is_empty());
    assert!(start.elapsed() >= short);
}

#[test]
fn a_component_runs_on_its_own_thread() {
    let prefix = unique_prefix("thread");
    let bus = Bus::open(&prefix, "main").unwrap();
    let mut commands = bus.subscriber::<TractionCommand>().unwrap();
    let mut states = bus.publisher::<JointState>().unwrap();
    // A component that answers each joint state until the state publisher leaves.
    let component = spawn(&prefix, "driver", |bus| {
        let mut states = bus.subscriber::<JointState>()?;
        let mut publisher = bus.publisher::<TractionCommand>()?;
        while states.liveness(TIMEOUT) != Liveness::Gone {
            if let Some(state) = states.wait(Duration::from_millis(10))? {
                publisher.publish(&TractionCommand {
                    header: state.header,
                    speed: state.wheels.velocity,
                })?;
            }
        }
        Ok(())
    });
    states.wait_for_subscribers(1, TIMEOUT).unwrap();
    for k in 0..3 {
        let mut state = JointState::default();
        state.header.stamp_ns = 100 + k;
        state.wheels.velocity = [k as f64; 4];
        states.publish(&state).unwrap();
        let command = commands.wait(TIMEOUT).unwrap().expect("a command");
        assert_eq!(
            command.header,
            Header {
                stamp_ns: 100 + k,
                seq: k
            }
        );
        assert_eq!(command.speed, [k as f64; 4]);
    }
    drop(states);
    component.join().unwrap().unwrap();
}
