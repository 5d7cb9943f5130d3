//! The message types of the bus.
//!
//! Every message is `#[repr(C)]`, self-contained (no heap, no pointers) and starts with a
//! [`Header`]: a `u64` nanosecond stamp and a sequence number. Frames follow REP 103 (x forward,
//! y left, z up), units are SI, angles radians. Arrays of four use the module order of
//! `rosi-kinematics`: 1 front-right, 2 rear-right, 3 front-left, 4 rear-left. Quaternions are
//! stored in `[x, y, z, w]` order.
//!
//! The types are declared here and nowhere else, so that every process agrees on their layout
//! and iceoryx2 type name.

mod clock;
mod command;
mod estimate;
mod geometry;
mod header;
mod laser_scan;
mod point_cloud;
mod sensor;

pub use clock::{Clock, ClockAck};
pub use command::{FlipperCommand, TractionCommand};
pub use estimate::{ControllerStatus, GroundTruth, NegotiationState, Odometry};
pub use geometry::{PoseMsg, TwistMsg};
pub use header::Header;
pub use laser_scan::{LASER_SCAN_CAPACITY, LaserScan};
pub use point_cloud::{CloudPoint, POINT_CLOUD_CAPACITY, PointCloud};
pub use sensor::{Imu, JointArray, JointState};

use crate::error::CapacityError;
use iceoryx2::prelude::ZeroCopySend;

/// A type that travels on the bus. Only the types of this module implement it (the trait is
/// sealed), so every process agrees on the layout of every topic.
///
/// # Safety
///
/// The implementing type is `#[repr(C)]` and built only from integers and floats (directly, in
/// arrays or in nested structs of the same kind): no `bool`, no enum, no reference, no pointer.
/// Every bit pattern of such a type is a valid value, so the bus may hand out a loaned sample
/// whose shared memory still holds a previous message, without zeroing it first (that is what
/// makes a [`PointCloud`] free to publish).
pub unsafe trait Message:
    sealed::Sealed + ZeroCopySend + core::fmt::Debug + Send + 'static
{
    /// The service name of the topic, relative to the bus prefix (for example `joint_state`).
    const TOPIC: &'static str;

    /// The stamp and sequence number.
    fn header(&self) -> &Header;

    /// The stamp and sequence number, mutably.
    fn header_mut(&mut self) -> &mut Header;

    /// Checks the message's own counts against its capacity; the bus rejects a received message
    /// that fails it, so a count above capacity is never silently truncated.
    fn validate(&self) -> Result<(), CapacityError> {
        Ok(())
    }

    /// Overwrites `self` with a bitwise copy of `source` (for types too large to be `Copy`).
    fn copy_from(&mut self, source: &Self)
    where
        Self: Sized,
    {
        // SAFETY: a `Message` is plain data (integers and floats, no `Drop`), so a bitwise copy
        // is a valid value; `&mut self` and `&source` cannot overlap.
        unsafe { core::ptr::copy_nonoverlapping(source, self, 1) }
    }
}

mod sealed {
    /// Keeps [`Message`](super::Message) to the types of this crate.
    pub trait Sealed {}
}

/// Implements [`Message`] for a type with a `header` field.
macro_rules! impl_message {
    ($ty:ty, $topic:literal) => {
        impl_message!($ty, $topic, |_msg| Ok(()));
    };
    ($ty:ty, $topic:literal, |$msg:ident| $validate:expr) => {
        impl $crate::messages::sealed::Sealed for $ty {}

        // SAFETY: the type is `#[repr(C)]` and holds only integers and floats (see its
        // declaration), so every bit pattern is a valid value.
        unsafe impl $crate::messages::Message for $ty {
            const TOPIC: &'static str = $topic;

            fn header(&self) -> &$crate::messages::Header {
                &self.header
            }

            fn header_mut(&mut self) -> &mut $crate::messages::Header {
                &mut self.header
            }

            fn validate(&self) -> Result<(), $crate::error::CapacityError> {
                let $msg = self;
                $validate
            }
        }
    };
}
pub(crate) use impl_message;
