//! The bus handle of a component: an iceoryx2 node plus the service prefix of the run.

use crate::error::BusError;
use crate::messages::Message;
use crate::publisher::Publisher;
use crate::subscriber::Subscriber;
use crate::topic::Topic;
use iceoryx2::prelude::*;
use std::rc::Rc;
use std::sync::atomic::{AtomicU64, Ordering};

/// One component's connection to the bus. Every topic lives under the bus prefix:
/// `<prefix>/<topic>`, for example `rosi/run-7/joint_state`, so that two runs (or two tests)
/// with different prefixes never see each other's data.
///
/// A `Bus` belongs to one thread; a component running as a thread opens its own ([`spawn`]).
/// Opening a bus first removes the stale resources of dead processes (for example after a
/// `kill -9`), so a new run starts cleanly.
#[derive(Debug)]
pub struct Bus {
    node: Rc<Node<ipc::Service>>,
    prefix: String,
    stale_nodes_removed: u64,
}

impl Bus {
    /// Opens the bus under `prefix` (for example `rosi/run-7`) as the node `name` (for example
    /// `controller`). `prefix` and `name` use letters, digits, `_`, `-`, `.` and, for the
    /// prefix, `/` between non-empty parts.
    pub fn open(prefix: &str, name: &str) -> Result<Self, BusError> {
        check_name(prefix, true)?;
        check_name(name, false)?;
        let node_name = NodeName::new(name).map_err(|e| BusError::InvalidName {
            name: name.to_owned(),
            reason: format!("{e:?}"),
        })?;
        // Every ROSI process uses the same built-in configuration (no iceoryx2 configuration
        // file is read, so all agree); in it dead processes' resources are removed when a node
        // is created or a service opened.
        let mut config = Config::default();
        config.global.node.cleanup_dead_nodes_on_creation = true;
        config.global.node.cleanup_dead_nodes_on_destruction = true;
        config.global.service.cleanup_dead_nodes_on_open = true;
        let node = NodeBuilder::new()
            .config(&config)
            .name(&node_name)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| BusError::Node(format!("{e:?}")))?;
        let cleanup = node.try_cleanup_dead_nodes();
        Ok(Self {
            node: Rc::new(node),
            prefix: prefix.to_owned(),
            stale_nodes_removed: cleanup.cleanups,
        })
    }

    /// The service prefix.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// The full service name of `topic`: `<prefix>/<topic>`.
    pub fn service_name(&self, topic: &str) -> String {
        format!("{}/{topic}", self.prefix)
    }

    /// Number of dead nodes whose resources were removed when this bus was opened.
    pub fn stale_nodes_removed(&self) -> u64 {
        self.stale_nodes_removed
    }

    /// Removes the resources of dead processes now; returns how many nodes were removed.
    pub fn remove_stale_resources(&self) -> u64 {
        self.node.try_cleanup_dead_nodes().cleanups
    }

    /// A publisher on `T`'s topic ([`Message::TOPIC`]).
    pub fn publisher<T: Message>(&self) -> Result<Publisher<T>, BusError> {
        self.publisher_on(T::TOPIC)
    }

    /// A subscriber on `T`'s topic ([`Message::TOPIC`]).
    pub fn subscriber<T: Message>(&self) -> Result<Subscriber<T>, BusError> {
        self.subscriber_on(T::TOPIC)
    }

    /// A publisher of `T` on another topic (for example a second laser: `laser_scan/rear`).
    pub fn publisher_on<T: Message>(&self, topic: &str) -> Result<Publisher<T>, BusError> {
        Publisher::new(self.topic(topic)?)
    }

    /// A subscriber of `T` on another topic.
    pub fn subscriber_on<T: Message>(&self, topic: &str) -> Result<Subscriber<T>, BusError> {
        Subscriber::new(Rc::clone(&self.node), self.topic(topic)?)
    }

    fn topic<T: Message>(&self, topic: &str) -> Result<Topic<T>, BusError> {
        check_name(topic, true)?;
        Topic::open(&self.node, self.service_name(topic))
    }
}

/// Runs `component` on its own thread with its own bus, opened under `prefix` as `name`.
pub fn spawn<F>(
    prefix: &str,
    name: &str,
    component: F,
) -> std::thread::JoinHandle<Result<(), BusError>>
where
    F: FnOnce(Bus) -> Result<(), BusError> + Send + 'static,
{
    let (prefix, name) = (prefix.to_owned(), name.to_owned());
    std::thread::spawn(move || component(Bus::open(&prefix, &name)?))
}

/// A prefix no other run or test uses: `rosi/<label>-<pid>-<time>-<counter>`.
pub fn unique_prefix(label: &str) -> String {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    format!("rosi/{label}-{}-{nanos}-{n}", std::process::id())
}

/// Refuses names that would not make clean service paths.
fn check_name(name: &str, slashes: bool) -> Result<(), BusError> {
    let bad = |reason: &str| BusError::InvalidName {
        name: name.to_owned(),
        reason: reason.to_owned(),
    };
    if name.is_empty() || name.len() > 200 {
        return Err(bad("must have 1 to 200 characters"));
    }
    if !slashes && name.contains('/') {
        return Err(bad("'/' is not allowed"));
    }
    for part in name.split('/') {
        if part.is_empty() {
            return Err(bad("empty path part (leading, trailing or double '/')"));
        }
        if let Some(c) = part
            .chars()
            .find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.')))
        {
            return Err(bad(&format!("character {c:?} is not allowed")));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_checked() {
        assert!(check_name("rosi/run-1", true).is_ok());
        assert!(check_name("rosi/run-1", false).is_err());
        for bad in ["", "/rosi", "rosi/", "rosi//a", "ro si", "rosi/ü"] {
            assert!(check_name(bad, true).is_err(), "{bad:?}");
        }
        assert!(matches!(
            Bus::open("rosi/ok", "a b"),
            Err(BusError::InvalidName { .. })
        ));
    }

    #[test]
    fn unique_prefixes_differ() {
        assert_ne!(unique_prefix("t"), unique_prefix("t"));
        assert!(check_name(&unique_prefix("t"), true).is_ok());
    }
}
