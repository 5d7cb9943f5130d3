//! Publishing: loan a sample in shared memory, write it in place, send it.

use crate::error::BusError;
use crate::messages::Message;
use crate::topic::Topic;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher as IoxPublisher;
use iceoryx2::prelude::*;
use iceoryx2::sample_mut::SampleMut;
use iceoryx2::service::port_factory::publish_subscribe;
use std::time::{Duration, Instant};

/// Sends messages of type `T` on one topic; it numbers them (`header.seq`) and wakes the
/// subscribers after each.
///
/// A subscriber only receives what was sent after it connected, and iceoryx2 discards the
/// messages still queued from a publisher that is dropped: keep a publisher until its last
/// messages were read (for example until its peers leave, or for a lock-step tick).
pub struct Publisher<T: Message> {
    name: String,
    data: publish_subscribe::PortFactory<ipc::Service, T, ()>,
    publisher: IoxPublisher<ipc::Service, T, ()>,
    notifier: Notifier<ipc::Service>,
    seq: u64,
}

impl<T: Message> core::fmt::Debug for Publisher<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Publisher")
            .field("service", &self.name)
            .field("seq", &self.seq)
            .finish()
    }
}

impl<T: Message> Publisher<T> {
    /// A publisher on `topic`.
    pub(crate) fn new(topic: Topic<T>) -> Result<Self, BusError> {
        let Topic { name, data, event } = topic;
        let publisher = data
            .publisher_builder()
            .create()
            .map_err(|e| crate::topic::service_error(&name, e))?;
        let notifier = event
            .notifier_builder()
            .create()
            .map_err(|e| crate::topic::service_error(&name, e))?;
        Ok(Self {
            name,
            data,
            publisher,
            notifier,
            seq: 0,
        })
    }

    /// The full service name.
    pub fn service(&self) -> &str {
        &self.name
    }

    /// Loans a sample in shared memory to fill in place and [`send`](Loan::send).
    ///
    /// The sample is not cleared: it may still hold an earlier message of this topic (every
    /// field of a [`Message`] is valid for any bit pattern). Write every field you send; for a
    /// [`PointCloud`](crate::PointCloud) call `clear` first.
    pub fn loan(&mut self) -> Result<Loan<'_, T>, BusError> {
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| self.send_error(e))?;
        // SAFETY: the sample lives in shared memory that the kernel zero-fills on creation and
        // that earlier samples of this topic only ever overwrote with values of `T`; `T:
        // Message` guarantees that every bit pattern is a valid `T`.
        let sample = unsafe { sample.assume_init() };
        Ok(Loan {
            sample,
            publisher: self,
        })
    }

    /// Sends a copy of `message` (its `header.seq` is replaced by the publisher's count).
    /// Prefer [`loan`](Self::loan) for large messages.
    pub fn publish(&mut self, message: &T) -> Result<(), BusError> {
        let mut loan = self.loan()?;
        loan.copy_from(message);
        loan.send()
    }

    /// Number of subscribers connected to the topic.
    pub fn subscriber_count(&self) -> usize {
        self.data.dynamic_config().number_of_subscribers()
    }

    /// Waits (polling every millisecond; meant for start-up) until the topic has at least `n`
    /// subscribers, so that nothing sent afterwards is missed by them.
    pub fn wait_for_subscribers(&self, n: usize, timeout: Duration) -> Result<(), BusError> {
        let start = Instant::now();
        while self.subscriber_count() < n {
            if start.elapsed() > timeout {
                return Err(BusError::Timeout {
                    what: format!("{n} subscriber(s) on {}", self.name),
                    timeout,
                });
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        Ok(())
    }

    fn send_error(&self, e: impl core::fmt::Debug) -> BusError {
        BusError::Send {
            service: self.name.clone(),
            reason: format!("{e:?}"),
        }
    }
}

/// A message being written in shared memory; [`send`](Self::send) publishes it, dropping it
/// discards it.
pub struct Loan<'a, T: Message> {
    sample: SampleMut<ipc::Service, T, ()>,
    publisher: &'a mut Publisher<T>,
}

impl<T: Message> Loan<'_, T> {
    /// Publishes the message with the next sequence number and wakes the subscribers.
    pub fn send(self) -> Result<(), BusError> {
        let Loan {
            mut sample,
            publisher,
        } = self;
        sample.payload_mut().header_mut().seq = publisher.seq;
        sample.send().map_err(|e| publisher.send_error(e))?;
        publisher.seq += 1;
        publisher
            .notifier
            .notify()
            .map_err(|e| publisher.send_error(e))?;
        Ok(())
    }
}

impl<T: Message> core::ops::Deref for Loan<'_, T> {
    type Target = T;

    fn deref(&self) -> &T {
        self.sample.payload()
    }
}

impl<T: Message> core::ops::DerefMut for Loan<'_, T> {
    fn deref_mut(&mut self) -> &mut T {
        self.sample.payload_mut()
    }
}
