//! Every message type round-trips through a second process; names isolate runs; a type
//! mismatch between processes is a clear error.

use crate::peer::Peer;
use rosi_bus::*;
use std::time::Duration;

const TIMEOUT: Duration = Duration::from_secs(20);

/// Four distinct values starting at `start`.
fn four(start: f64) -> [f64; 4] {
    [start, start + 0.25, start - 1.5, start * 3.0]
}

/// Starts an echo peer for `T` and returns the bus, the publisher, the echo subscriber, the peer.
fn echo_setup<T: Message>() -> (Bus, Publisher<T>, Subscriber<T>, Peer) {
    let prefix = unique_prefix(T::TOPIC);
    let bus = Bus::open(&prefix, "test").unwrap();
    let echoed = bus
        .subscriber_on::<T>(&format!("{}/echo", T::TOPIC))
        .unwrap();
    let publisher = bus.publisher::<T>().unwrap();
    let peer = Peer::start(&["echo", &prefix, T::TOPIC, "1"]);
    publisher.wait_for_subscribers(1, TIMEOUT).unwrap();
    (bus, publisher, echoed, peer)
}

/// Sends `message` to an echo peer and checks that exactly it comes back.
fn round_trip<T: Message + PartialEq>(message: &T) {
    let (_bus, mut publisher, mut echoed, peer) = echo_setup::<T>();
    publisher.publish(message).unwrap();
    let back = echoed.wait(TIMEOUT).unwrap().expect("the echo");
    assert_eq!(*back, *message);
    drop(publisher);
    let (ok, err) = peer.finish();
    assert!(ok, "peer failed: {err}");
}

fn pose(start: f64) -> PoseMsg {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    PoseMsg {
        position: [start, -start, 0.5 * start],
        orientation: [0.0, 0.0, h, h],
    }
}

fn twist(start: f64) -> TwistMsg {
    TwistMsg {
        linear: [start, 0.1, -0.2],
        angular: [0.01, -start, 0.3],
    }
}

#[test]
fn joint_state_round_trips() {
    round_trip(&JointState {
        header: Header::at(1_000_000_007),
        wheels: JointArray {
            position: four(1.0),
            velocity: four(2.0),
            effort: four(3.0),
        },
        flippers: JointArray {
            position: four(4.0),
            velocity: four(5.0),
            effort: four(6.0),
        },
    });
}

#[test]
fn imu_round_trips() {
    round_trip(&Imu {
        header: Header::at(11),
        orientation: [0.1, 0.2, 0.3, 0.927_361_8],
        angular_velocity: [0.01, -0.02, 0.5],
        linear_acceleration: [0.3, -0.1, 9.81],
    });
}

#[test]
fn flipper_command_round_trips() {
    round_trip(&FlipperCommand {
        header: Header::at(12),
        speed: four(0.2),
    });
}

#[test]
fn traction_command_round_trips() {
    let drive = rosi_kinematics::SkidSteer::from_geometry(&rosi_kinematics::RobotGeometry::rosi());
    round_trip(&TractionCommand::from_body_velocity(&drive, 0.5, 0.2, 13));
}

#[test]
fn laser_scan_round_trips() {
    let ranges: Vec<f32> = (0..1081).map(|i| 0.5 + i as f32 * 0.01).collect();
    let scan = LaserScan::new(Header::at(14), -2.356, 0.004_363, 0.1, 30.0, &ranges).unwrap();
    round_trip(&scan);
}

#[test]
fn odometry_round_trips() {
    round_trip(&Odometry {
        header: Header::at(15),
        pose: pose(1.5),
        twist: twist(0.4),
    });
}

#[test]
fn ground_truth_round_trips() {
    round_trip(&GroundTruth {
        header: Header::at(16),
        pose: pose(-2.0),
        twist: twist(-0.3),
    });
}

#[test]
fn controller_status_round_trips() {
    let mut status = ControllerStatus {
        header: Header::at(17),
        reference: 0.42,
        output: 0.40,
        predicted: 0.41,
        error: 0.02,
        command: four(-0.2),
        ..ControllerStatus::default()
    };
    status.set_state(NegotiationState::C);
    round_trip(&status);
}

#[test]
fn clock_and_ack_round_trip() {
    round_trip(&Clock {
        header: Header::at(18),
        tick: 9,
        step_ns: 10_000_000,
    });
    round_trip(&ClockAck {
        header: Header::at(19),
        tick: 9,
    });
}

#[test]
fn full_point_cloud_round_trips_in_place() {
    let (_bus, mut publisher, mut echoed, peer) = echo_setup::<PointCloud>();
    let point = |i: usize| CloudPoint {
        position: [i as f32 * 1e-3, -(i as f32) * 2e-3, (i % 16) as f32 * 0.1],
        intensity: (i % 256) as f32,
        time_offset_ns: i as u32 * 3051,
        ring: (i % 16) as u16,
    };
    let mut cloud = publisher.loan().unwrap();
    cloud.header = Header::at(20);
    cloud.clear();
    for i in 0..POINT_CLOUD_CAPACITY {
        cloud.push(point(i)).unwrap();
    }
    assert!(cloud.push(point(0)).is_err(), "a full cloud takes no more");
    cloud.send().unwrap();
    let back = echoed.wait(TIMEOUT).unwrap().expect("the echo");
    assert_eq!(back.header, Header::at(20));
    assert_eq!(back.len(), POINT_CLOUD_CAPACITY);
    assert!(
        back.points()
            .iter()
            .enumerate()
            .all(|(i, p)| *p == point(i))
    );
    drop(publisher);
    let (ok, err) = peer.finish();
    assert!(ok, "peer failed: {err}");
}

#[test]
fn a_type_mismatch_between_processes_names_the_service() {
    let prefix = unique_prefix("mismatch");
    let bus = Bus::open(&prefix, "test").unwrap();
    let _publisher = bus.publisher::<JointState>().unwrap();
    let (ok, err) = Peer::start(&["open", &prefix, "imu", "joint_state"]).finish();
    assert!(!ok);
    let service = format!("{prefix}/joint_state");
    assert!(
        err.contains(&format!("service {service} carries another message type")),
        "{err}"
    );
}

#[test]
fn a_type_mismatch_in_process_is_typed() {
    let bus = Bus::open(&unique_prefix("mismatch"), "test").unwrap();
    let _publisher = bus.publisher::<FlipperCommand>().unwrap();
    match bus.subscriber_on::<TractionCommand>("flipper_command") {
        Err(BusError::TypeMismatch { service, expected }) => {
            assert_eq!(service, bus.service_name("flipper_command"));
            assert!(expected.ends_with("TractionCommand"));
        }
        other => panic!("expected a type mismatch, got {other:?}"),
    }
}

#[test]
fn prefixes_isolate_runs() {
    let a = Bus::open(&unique_prefix("iso"), "a").unwrap();
    let b = Bus::open(&unique_prefix("iso"), "b").unwrap();
    let mut sub_a = a.subscriber::<Imu>().unwrap();
    let mut sub_b = b.subscriber::<Imu>().unwrap();
    let mut pub_a = a.publisher::<Imu>().unwrap();
    pub_a.publish(&Imu::default()).unwrap();
    assert!(sub_a.wait(TIMEOUT).unwrap().is_some());
    assert!(sub_b.wait(Duration::from_millis(50)).unwrap().is_none());
    assert_eq!(sub_b.publisher_count(), 0);
}
