//! How many messages a subscriber queues before the oldest is dropped: 256 KiB of them, 4 to 64,
//! so that a free-running subscriber (a recorder) rides out a burst of telemetry.

use rosi_bus::*;

/// Publishes `n` copies of `msg` before a subscriber reads (the publisher numbers them 0, 1,
/// ...), then returns the sequence numbers it receives.
fn burst<T: Message>(bus: &Bus, msg: Box<T>, n: u64) -> Vec<u64> {
    let mut subscriber = bus.subscriber::<T>().unwrap();
    let mut publisher = bus.publisher::<T>().unwrap();
    for _ in 0..n {
        publisher.publish(&msg).unwrap();
    }
    std::iter::from_fn(|| subscriber.receive().unwrap().map(|m| m.header().seq)).collect()
}

#[test]
fn a_burst_of_small_messages_is_queued_whole_and_clouds_keep_the_latest_four() {
    let bus = Bus::open(&unique_prefix("queue"), "test").unwrap();
    // 1.6 s of 40 Hz telemetry, all of it, in order.
    assert_eq!(
        burst(&bus, Box::<JointState>::default(), 64),
        (0..64).collect::<Vec<_>>()
    );
    // Beyond the queue the oldest go.
    assert_eq!(
        burst(&bus, Box::<Imu>::default(), 70),
        (6..70).collect::<Vec<_>>()
    );
    // 44 laser scans of 1440 ranges fit in 256 KiB.
    assert_eq!(burst(&bus, Box::<LaserScan>::default(), 44).len(), 44);
    // Four VLP-16 clouds (786 KB each), the latest.
    assert_eq!(burst(&bus, PointCloud::new_boxed(), 6), vec![2, 3, 4, 5]);
}
