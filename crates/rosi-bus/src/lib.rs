//! Zero-copy message bus of the ROSI framework on iceoryx2 shared memory, with a lock-step
//! simulation clock.
//!
//! # Messages
//!
//! The [`messages`] are `#[repr(C)]` plain data that iceoryx2 moves without copying; each starts
//! with a [`Header`] (a `u64` nanosecond stamp and a sequence number). Frames REP 103, SI units,
//! quaternions `[x, y, z, w]`, arrays of four in module order (1 front-right, 2 rear-right,
//! 3 front-left, 4 rear-left). Each type has its topic ([`Message::TOPIC`]).
//!
//! # Nodes
//!
//! A component opens a [`Bus`] under the run's prefix (every service is `<prefix>/<topic>`),
//! creates [`Publisher`]s and [`Subscriber`]s, and waits for input with
//! [`Subscriber::wait`] or, over several subscribers, a [`Waiter`] (an iceoryx2 WaitSet). It
//! runs on its own thread ([`spawn`]) or in its own process. Publishing loans a sample in
//! shared memory and writes it in place ([`Publisher::loan`]), so a [`PointCloud`] is never
//! copied; a received message is read in place ([`Received`]).
//!
//! In simulation the clock owner drives a [`ClockOwner::lock_step`] clock and every
//! [`ClockParticipant`] acknowledges each tick, so runs are deterministic; on the robot
//! components run free ([`ClockOwner::free_running`]).
//!
//! # Failures
//!
//! Opening a bus removes the resources that killed processes left behind.
//! [`Subscriber::liveness`] reports a publisher that went away or fell silent. A message above
//! its capacity is an error ([`CapacityError`]), never truncated; a topic opened with another
//! message type is [`BusError::TypeMismatch`] naming the service.
//!
//! ```
//! use rosi_bus::{Bus, JointState, unique_prefix};
//! use std::time::Duration;
//!
//! let bus = Bus::open(&unique_prefix("doc"), "example")?;
//! let mut subscriber = bus.subscriber::<JointState>()?;
//! let mut publisher = bus.publisher::<JointState>()?;
//! let mut msg = publisher.loan()?;
//! *msg = JointState::default();
//! msg.header.stamp_ns = 42;
//! msg.flippers.position = [0.5; 4];
//! msg.send()?;
//! let received = subscriber.wait(Duration::from_secs(1))?.expect("a message");
//! assert_eq!(received.header.stamp_ns, 42);
//! assert_eq!(received.flippers.position, [0.5; 4]);
//! # Ok::<(), rosi_bus::BusError>(())
//! ```

mod bus;
mod deadline;
pub mod error;
mod liveness;
mod lockstep;
pub mod messages;
mod publisher;
mod subscriber;
mod topic;
mod waitset;

pub use bus::{Bus, spawn, unique_prefix};
pub use deadline::{Deadline, GRACE};
pub use error::{BusError, CapacityError, UnknownState};
pub use liveness::Liveness;
pub use lockstep::{ClockOwner, ClockParticipant};
pub use messages::{
    Clock, ClockAck, CloudPoint, ControllerStatus, FlipperCommand, GroundTruth, Header, Imu,
    JointArray, JointState, LASER_SCAN_CAPACITY, LaserScan, Message, NegotiationState, Odometry,
    POINT_CLOUD_CAPACITY, PointCloud, PoseMsg, TractionCommand, TwistMsg,
};
pub use publisher::{Loan, Publisher};
pub use subscriber::{Received, Subscriber};
pub use waitset::{Waitable, Waiter};
