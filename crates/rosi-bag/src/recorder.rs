//! The recorder node: subscribes to every bus topic and writes each message into a bag.
//!
//! In simulation it is a lock-step participant ([`RECORDER_NODE`]): the clock owner waits
//! for its acknowledgement of every tick, and it acknowledges only after it has written what
//! was published before the tick, so nothing is dropped however slow the disk or the
//! compression is. It also waits on every topic between ticks, so the participants' answers
//! to a tick (commands, status) are written as they arrive, the last tick's included. On the
//! robot it runs free until its stop flag is set ([`Mode::FreeRunning`]); there nothing waits
//! for it, so create it ([`Recorder::new`] subscribes) before the nodes whose messages it
//! must not miss start, and [`Recorder::run`] it on its own thread.
//!
//! Each topic's count of messages recorded is compared with the count published, from the
//! bus sequence numbers (a publisher numbers its messages 0, 1, 2, ...): a gap is a loss.
//!
//! Ctrl-C: [`install_interrupt_handler`] makes SIGINT set a flag (a second SIGINT kills as
//! usual); the recorder sees it within [`POLL`], finishes the bag and returns with
//! [`RecordSummary::interrupted`] set.

use crate::convert::BagTopic;
use crate::error::BagError;
use crate::writer::BagWriter;
use rosi_bus::{
    Bus, BusError, Clock, ClockParticipant, ControllerStatus, Deadline, FlipperCommand,
    GroundTruth, Imu, JointState, LaserScan, Liveness, Odometry, PointCloud, Subscriber,
    TractionCommand, Waitable, Waiter,
};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;
use thiserror::Error;

/// The lock-step participant name of the recorder.
pub const RECORDER_NODE: &str = "recorder";
/// How long the recorder blocks before it checks the clock owner and the stop flags.
pub const POLL: Duration = Duration::from_millis(100);

/// How the recorder follows the clock.
#[derive(Debug, Clone, Copy)]
pub enum Mode<'a> {
    /// As the lock-step participant [`RECORDER_NODE`], until the clock owner goes away; an
    /// owner silent for `timeout` is an error.
    LockStep {
        /// How long the owner may stay silent.
        timeout: Duration,
    },
    /// Free-running (the robot), until `stop` is set or SIGINT. Set `stop` only once the
    /// publishers whose last messages matter (the controller's final zero speeds) have sent
    /// them: what is queued then is still written.
    FreeRunning {
        /// Set to end the recording.
        stop: &'a AtomicBool,
    },
}

/// Why the recorder stopped early.
#[derive(Debug, Error)]
pub enum RecordError {
    /// The bus failed.
    #[error("recorder: bus: {0}")]
    Bus(#[from] BusError),
    /// The bag could not be written.
    #[error("recorder: {0}")]
    Bag(#[from] BagError),
}

/// One topic's messages: recorded, and published as the sequence numbers tell.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicRecord {
    /// The bag topic.
    pub topic: &'static str,
    /// Messages written.
    pub recorded: u64,
    /// Messages the publisher sent while the recorder was subscribed (last sequence number
    /// seen + 1; 0 if none was seen).
    pub published: u64,
}

/// What a recording wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordSummary {
    /// The bag.
    pub path: PathBuf,
    /// Per topic, in a fixed order.
    pub topics: Vec<TopicRecord>,
    /// Lock-step ticks followed.
    pub ticks: u64,
    /// Whether SIGINT ended it.
    pub interrupted: bool,
}

impl RecordSummary {
    /// Messages published but not recorded, over all topics.
    pub fn lost(&self) -> u64 {
        self.topics
            .iter()
            .map(|t| t.published.saturating_sub(t.recorded))
            .sum()
    }

    /// Messages recorded, over all topics.
    pub fn recorded(&self) -> u64 {
        self.topics.iter().map(|t| t.recorded).sum()
    }
}

impl std::fmt::Display for RecordSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "recorded {} messages into {} ({} lost){}",
            self.recorded(),
            self.path.display(),
            self.lost(),
            if self.interrupted {
                ", interrupted"
            } else {
                ""
            }
        )?;
        for t in self
            .topics
            .iter()
            .filter(|t| t.published > 0 || t.recorded > 0)
        {
            writeln!(
                f,
                "  {:40} {:>7} of {:>7}",
                t.topic, t.recorded, t.published
            )?;
        }
        Ok(())
    }
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_sigint(_: libc::c_int) {
    INTERRUPTED.store(true, Ordering::SeqCst);
    // A second Ctrl-C ends the process the usual way.
    // SAFETY: signal() is async-signal-safe; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGINT, libc::SIG_DFL);
    }
}

/// Makes SIGINT (Ctrl-C) ask the recorders of this process to finish their bags instead of
/// killing the process at once.
pub fn install_interrupt_handler() {
    let handler: extern "C" fn(libc::c_int) = on_sigint;
    // SAFETY: the handler only stores to an atomic and calls signal(), both async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, handler as libc::sighandler_t);
    }
}

/// Whether SIGINT arrived since [`install_interrupt_handler`].
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// One subscribed topic.
struct Tap<T: BagTopic> {
    subscriber: Subscriber<T>,
    recorded: u64,
    published: u64,
}

impl<T: BagTopic> Tap<T> {
    fn new(bus: &Bus) -> Result<Self, BusError> {
        Ok(Self {
            subscriber: bus.subscriber()?,
            recorded: 0,
            published: 0,
        })
    }

    /// Writes one queued message, if any; returns its stamp.
    fn record_one(&mut self, writer: &mut BagWriter) -> Result<Option<u64>, RecordError> {
        let Some(msg) = self.subscriber.receive()? else {
            return Ok(None);
        };
        writer.write(&*msg)?;
        self.recorded += 1;
        self.published = self.published.max(msg.header().seq + 1);
        Ok(Some(msg.header().stamp_ns))
    }
}

/// A [`Tap`] of any type.
trait AnyTap {
    /// Writes every queued message; returns how many.
    fn drain(&mut self, writer: &mut BagWriter) -> Result<u64, RecordError>;
    fn source(&self) -> &dyn Waitable;
    fn record(&self) -> TopicRecord;
}

impl<T: BagTopic> AnyTap for Tap<T> {
    fn drain(&mut self, writer: &mut BagWriter) -> Result<u64, RecordError> {
        let mut n = 0;
        while self.record_one(writer)?.is_some() {
            n += 1;
        }
        Ok(n)
    }

    fn source(&self) -> &dyn Waitable {
        &self.subscriber
    }

    fn record(&self) -> TopicRecord {
        TopicRecord {
            topic: T::ROS_TOPIC,
            recorded: self.recorded,
            published: self.published,
        }
    }
}

fn tap<T: BagTopic>(bus: &Bus) -> Result<Box<dyn AnyTap>, BusError> {
    Ok(Box::new(Tap::<T>::new(bus)?))
}

/// Writes every queued message of every tap.
fn drain_all(taps: &mut [Box<dyn AnyTap>], writer: &mut BagWriter) -> Result<u64, RecordError> {
    taps.iter_mut().try_fold(0, |n, t| Ok(n + t.drain(writer)?))
}

/// The recorder node, subscribed to every bus topic: create it before the publishers it
/// must not miss start, then [`run`](Self::run) it.
pub struct Recorder<'a> {
    taps: Vec<Box<dyn AnyTap>>,
    clock: Tap<Clock>,
    waiter: Waiter,
    participant: Option<ClockParticipant>,
    mode: Mode<'a>,
    writer: BagWriter,
}

impl<'a> Recorder<'a> {
    /// Subscribes to every bus topic of `bus` (from now on nothing published on it is missed)
    /// and, in lock-step, joins the clock as [`RECORDER_NODE`] (waiting for its owner up to
    /// the mode's timeout). The bag is `writer`'s.
    pub fn new(bus: &Bus, writer: BagWriter, mode: Mode<'a>) -> Result<Self, RecordError> {
        let taps = vec![
            tap::<JointState>(bus)?,
            tap::<Imu>(bus)?,
            tap::<PointCloud>(bus)?,
            tap::<LaserScan>(bus)?,
            tap::<GroundTruth>(bus)?,
            tap::<Odometry>(bus)?,
            tap::<FlipperCommand>(bus)?,
            tap::<TractionCommand>(bus)?,
            tap::<ControllerStatus>(bus)?,
        ];
        let clock = Tap::<Clock>::new(bus)?;
        let waiter = Waiter::new()?;
        let participant = match mode {
            Mode::LockStep { timeout } => {
                Some(ClockParticipant::join(bus, RECORDER_NODE, timeout)?)
            }
            Mode::FreeRunning { .. } => None,
        };
        Ok(Self {
            taps,
            clock,
            waiter,
            participant,
            mode,
            writer,
        })
    }

    /// Records until the clock owner goes away (lock-step) or the stop flag or SIGINT;
    /// finishes the bag (also when the bus fails) and returns what it recorded.
    pub fn run(self) -> Result<RecordSummary, RecordError> {
        let Self {
            mut taps,
            mut clock,
            waiter,
            mut participant,
            mode,
            mut writer,
        } = self;
        let (timeout, stop) = match mode {
            Mode::LockStep { timeout } => (timeout, None),
            Mode::FreeRunning { stop } => (Duration::MAX, Some(stop)),
        };
        let mut ticks = 0;
        let mut interrupted_by_signal = false;
        let mut deadline = Deadline::new(timeout);
        let result = (|| -> Result<(), RecordError> {
            loop {
                if interrupted() {
                    interrupted_by_signal = true;
                    return Ok(());
                }
                if stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
                    return Ok(());
                }
                let sources: Vec<&dyn Waitable> = taps
                    .iter()
                    .map(|t| t.source())
                    .chain(std::iter::once(&clock.subscriber as &dyn Waitable))
                    .collect();
                let ready = waiter.wait(&sources, POLL)?;
                // What was published before a tick is queued before it: write it first.
                let mut progress = drain_all(&mut taps, &mut writer)? > 0;
                while clock.record_one(&mut writer)?.is_some() {
                    progress = true;
                    ticks += 1;
                    if let Some(p) = participant.as_mut() {
                        let tick = p.next_tick()?;
                        drain_all(&mut taps, &mut writer)?;
                        p.ack(&tick)?;
                    }
                }
                if progress || !ready.is_empty() {
                    deadline.progress();
                    continue;
                }
                if participant.is_some() {
                    if clock.subscriber.liveness(Duration::MAX) == Liveness::Gone {
                        return Ok(());
                    }
                    if deadline.expired() {
                        // It joined before tick 0: `ticks` numbers the tick it waits for.
                        return Err(BusError::Timeout {
                            what: format!("clock tick {ticks} for the recorder"),
                            timeout,
                        }
                        .into());
                    }
                }
            }
        })();
        // The last answers to the last tick, then the summary, whatever ended the loop.
        let drained = drain_all(&mut taps, &mut writer);
        let topics = std::iter::once(AnyTap::record(&clock))
            .chain(taps.iter().map(|t| t.record()))
            .collect();
        let path = writer.path().to_path_buf();
        let finished = writer.finish();
        result?;
        drained?;
        finished?;
        Ok(RecordSummary {
            path,
            topics,
            ticks,
            interrupted: interrupted_by_signal,
        })
    }
}

/// Records every bus topic of `bus` into `writer`: [`Recorder::new`], then
/// [`Recorder::run`].
pub fn run_recorder(
    bus: &Bus,
    writer: BagWriter,
    mode: Mode<'_>,
) -> Result<RecordSummary, RecordError> {
    Recorder::new(bus, writer, mode)?.run()
}
