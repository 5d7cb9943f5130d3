//! Waiting on several subscribers at once with an iceoryx2 WaitSet.

use crate::error::BusError;
use crate::messages::Message;
use crate::subscriber::Subscriber;
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use std::time::{Duration, Instant};

/// Something a [`Waiter`] can wait on: a [`Subscriber`] of any message type.
pub trait Waitable: sealed::Source {}

mod sealed {
    use super::*;

    /// The parts a waiter needs; private so that only the bus implements it.
    pub trait Source {
        /// The listener woken by the source's publishers.
        fn listener(&self) -> &Listener<ipc::Service>;
        /// Whether data is queued.
        fn has_data(&self) -> bool;
    }
}

impl<T: Message> sealed::Source for Subscriber<T> {
    fn listener(&self) -> &Listener<ipc::Service> {
        Subscriber::listener(self)
    }

    fn has_data(&self) -> bool {
        self.has_samples()
    }
}

impl<T: Message> Waitable for Subscriber<T> {}

/// Blocks a thread until one of several subscribers has data (an event-driven component loop).
pub struct Waiter {
    waitset: WaitSet<ipc::Service>,
}

impl core::fmt::Debug for Waiter {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Waiter").finish_non_exhaustive()
    }
}

impl Waiter {
    /// A waiter (one per thread).
    pub fn new() -> Result<Self, BusError> {
        let waitset = WaitSetBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| waitset_error(format!("{e:?}")))?;
        Ok(Self { waitset })
    }

    /// Waits until at least one of `sources` has queued data, or `timeout` passes, and
    /// returns the indices (into `sources`) of those that have data; empty on timeout. The
    /// wake-up events are consumed here; the caller then receives the samples.
    pub fn wait(
        &self,
        sources: &[&dyn Waitable],
        timeout: Duration,
    ) -> Result<Vec<usize>, BusError> {
        let start = Instant::now();
        loop {
            let ready: Vec<usize> = (0..sources.len())
                .filter(|&i| sources[i].has_data())
                .collect();
            if !ready.is_empty() {
                return Ok(ready);
            }
            let Some(left) = timeout.checked_sub(start.elapsed()) else {
                return Ok(ready);
            };
            self.wait_for_events(sources, left)?;
        }
    }

    /// Blocks until one of the sources' listeners is notified (or `timeout`) and drains the
    /// notifications, so that the next wait does not wake for them again.
    fn wait_for_events(
        &self,
        sources: &[&dyn Waitable],
        timeout: Duration,
    ) -> Result<(), BusError> {
        let guards = sources
            .iter()
            .map(|s| self.waitset.attach_notification(s.listener()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| waitset_error(format!("{e:?}")))?;
        let mut failure = None;
        self.waitset
            .wait_and_process_once_with_timeout(
                |id| {
                    for (source, guard) in sources.iter().zip(&guards) {
                        if id.has_event_from(guard)
                            && let Err(e) = source.listener().try_wait(|_| {})
                        {
                            failure = Some(format!("{e:?}"));
                        }
                    }
                    CallbackProgression::Continue
                },
                timeout,
            )
            .map_err(|e| waitset_error(format!("{e:?}")))?;
        failure.map_or(Ok(()), |reason| Err(waitset_error(reason)))
    }
}

fn waitset_error(reason: String) -> BusError {
    BusError::Receive {
        service: "waitset".to_owned(),
        reason,
    }
}
