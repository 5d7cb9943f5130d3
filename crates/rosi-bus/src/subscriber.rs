//! Receiving: samples are read in place in shared memory; a listener wakes the waiting thread.

use crate::error::BusError;
use crate::liveness::Liveness;
use crate::messages::Message;
use crate::topic::Topic;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::subscriber::Subscriber as IoxSubscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::port_factory::publish_subscribe;
use std::rc::Rc;
use std::time::{Duration, Instant};

/// Receives messages of type `T` from one topic.
pub struct Subscriber<T: Message> {
    name: String,
    node: Rc<Node<ipc::Service>>,
    data: publish_subscribe::PortFactory<ipc::Service, T, ()>,
    subscriber: IoxSubscriber<ipc::Service, T, ()>,
    listener: Listener<ipc::Service>,
    created: Instant,
    last_receive: Option<Instant>,
    had_publisher: bool,
}

impl<T: Message> core::fmt::Debug for Subscriber<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Subscriber")
            .field("service", &self.name)
            .finish()
    }
}

impl<T: Message> Subscriber<T> {
    /// A subscriber on `topic`.
    pub(crate) fn new(node: Rc<Node<ipc::Service>>, topic: Topic<T>) -> Result<Self, BusError> {
        let Topic { name, data, event } = topic;
        let subscriber = data
            .subscriber_builder()
            .create()
            .map_err(|e| crate::topic::service_error(&name, e))?;
        let listener = event
            .listener_builder()
            .create()
            .map_err(|e| crate::topic::service_error(&name, e))?;
        Ok(Self {
            name,
            node,
            data,
            subscriber,
            listener,
            created: Instant::now(),
            last_receive: None,
            had_publisher: false,
        })
    }

    /// The full service name.
    pub fn service(&self) -> &str {
        &self.name
    }

    /// The oldest queued message, without blocking; `None` if there is none. A message whose
    /// count exceeds its capacity is an error (and is dropped).
    pub fn receive(&mut self) -> Result<Option<Received<T>>, BusError> {
        let sample = self.subscriber.receive().map_err(|e| BusError::Receive {
            service: self.name.clone(),
            reason: format!("{e:?}"),
        })?;
        let Some(sample) = sample else {
            return Ok(None);
        };
        self.last_receive = Some(Instant::now());
        self.had_publisher = true;
        sample
            .payload()
            .validate()
            .map_err(|source| BusError::Capacity {
                service: self.name.clone(),
                source,
            })?;
        Ok(Some(Received { sample }))
    }

    /// The newest queued message, dropping older ones; `None` if there is none.
    pub fn receive_latest(&mut self) -> Result<Option<Received<T>>, BusError> {
        let mut latest = None;
        while let Some(sample) = self.receive()? {
            latest = Some(sample);
        }
        Ok(latest)
    }

    /// The oldest queued message, blocking (without polling) up to `timeout` for one to
    /// arrive; `None` on timeout. A signal that interrupts the wait (SIGCONT after a stop,
    /// SIGCHLD, SIGWINCH, or SIGINT where the program handles it) only wakes it early.
    pub fn wait(&mut self, timeout: Duration) -> Result<Option<Received<T>>, BusError> {
        let start = Instant::now();
        loop {
            if let Some(sample) = self.receive()? {
                return Ok(Some(sample));
            }
            let Some(left) = timeout.checked_sub(start.elapsed()) else {
                return Ok(None);
            };
            match self.listener.timed_wait(|_| {}, left) {
                Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
                Err(e) => {
                    return Err(BusError::Receive {
                        service: self.name.clone(),
                        reason: format!("{e:?}"),
                    });
                }
            }
        }
    }

    /// Number of publishers on the topic (a killed publisher counts until dead nodes are
    /// cleaned; [`liveness`](Self::liveness) cleans them).
    pub fn publisher_count(&self) -> usize {
        self.data.dynamic_config().number_of_publishers()
    }

    /// Whether the topic's publishers are there and sending: first removes the resources of
    /// dead processes, then reports [`Liveness::Gone`] if every publisher went away (after one
    /// was seen), [`Liveness::Silent`] if nothing arrived for longer than `silence` (counted
    /// from the subscriber's creation until the first message).
    pub fn liveness(&mut self, silence: Duration) -> Liveness {
        self.node.try_cleanup_dead_nodes();
        let since = self.last_receive.unwrap_or(self.created).elapsed();
        if self.publisher_count() == 0 {
            return if self.had_publisher {
                Liveness::Gone
            } else {
                Liveness::NoPublisher
            };
        }
        self.had_publisher = true;
        if since > silence {
            Liveness::Silent { since }
        } else {
            Liveness::Alive
        }
    }

    /// The listener that wakes this subscriber.
    pub(crate) fn listener(&self) -> &Listener<ipc::Service> {
        &self.listener
    }

    /// Whether samples are queued.
    pub(crate) fn has_samples(&self) -> bool {
        self.subscriber.has_samples().unwrap_or(true)
    }
}

/// A received message, read in place in shared memory (dereferences to `T`); it returns its
/// sample to the publisher when dropped.
pub struct Received<T: Message> {
    sample: Sample<ipc::Service, T, ()>,
}

impl<T: Message> core::ops::Deref for Received<T> {
    type Target = T;

    fn deref(&self) -> &T {
        self.sample.payload()
    }
}

impl<T: Message> core::fmt::Debug for Received<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        self.sample.payload().fmt(f)
    }
}
