//! Opening the iceoryx2 services behind a topic: a publish-subscribe service for the data and an
//! event service of the same name that wakes the subscribers.

use crate::error::BusError;
use crate::messages::Message;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};
use iceoryx2::service::port_factory::{event, publish_subscribe};

/// Publishers one topic may have (several sources, e.g. a replay next to a driver).
const MAX_PUBLISHERS: usize = 4;
/// Subscribers one topic may have (controller, odometry, recorder, ...).
const MAX_SUBSCRIBERS: usize = 8;
/// Bytes of samples a subscriber queues before the oldest is dropped: a free-running
/// subscriber (the recorder of `rosi-cli run`) must ride out a burst, such as the telemetry a
/// paced robot sends at once after a stall of the machine, while a queue of VLP-16 clouds stays
/// a few megabytes.
const QUEUE_BYTES: usize = 256 * 1024;
/// Fewest and most samples a subscriber queues: 64 is 1.6 s of 40 Hz telemetry.
const BUFFER_SIZES: (usize, usize) = (4, 64);
/// Samples a subscriber may hold at once.
const MAX_BORROWED: usize = 2;

/// The two services of one topic.
pub(crate) struct Topic<T: Message> {
    /// Full service name, `<prefix>/<topic>`.
    pub(crate) name: String,
    /// The data.
    pub(crate) data: publish_subscribe::PortFactory<ipc::Service, T, ()>,
    /// The wake-up events.
    pub(crate) event: event::PortFactory<ipc::Service>,
}

impl<T: Message> Topic<T> {
    /// Opens (or creates) the services named `name` on `node`.
    pub(crate) fn open(node: &Node<ipc::Service>, name: String) -> Result<Self, BusError> {
        let service_name = ServiceName::new(&name).map_err(|e| BusError::InvalidName {
            name: name.clone(),
            reason: format!("{e:?}"),
        })?;
        let data = node
            .service_builder(&service_name)
            .publish_subscribe::<T>()
            .max_publishers(MAX_PUBLISHERS)
            .max_subscribers(MAX_SUBSCRIBERS)
            .subscriber_max_buffer_size(buffer_size::<T>())
            .subscriber_max_borrowed_samples(MAX_BORROWED)
            .history_size(0)
            .enable_safe_overflow(true)
            .open_or_create()
            .map_err(|e| match e {
                PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
                    PublishSubscribeOpenError::IncompatibleTypes,
                ) => BusError::TypeMismatch {
                    service: name.clone(),
                    expected: core::any::type_name::<T>(),
                },
                e => service_error(&name, e),
            })?;
        let event = node
            .service_builder(&service_name)
            .event()
            .max_notifiers(MAX_PUBLISHERS)
            .max_listeners(MAX_SUBSCRIBERS)
            .open_or_create()
            .map_err(|e| service_error(&name, e))?;
        Ok(Self { name, data, event })
    }
}

/// Samples a subscriber of `T` queues: [`QUEUE_BYTES`] of them, within [`BUFFER_SIZES`].
pub(crate) fn buffer_size<T>() -> usize {
    (QUEUE_BYTES / size_of::<T>().max(1)).clamp(BUFFER_SIZES.0, BUFFER_SIZES.1)
}

/// A service failure of `name`.
pub(crate) fn service_error(name: &str, e: impl core::fmt::Debug) -> BusError {
    BusError::Service {
        service: name.to_owned(),
        reason: format!("{e:?}"),
    }
}
