//! The bridge node: ROS 2 telemetry to the bus, bus commands to ROS 2, through the profile.
//!
//! [`Bridge::start`] joins the DDS domain of the profile as a ROS 2 node (ros2-client, with
//! its spinner running, so the ROS 2 graph discovers it) and opens the bus under a prefix.
//! Two threads do the work:
//!
//! - **telemetry**: flipper positions, track speeds, IMU, point cloud and laser scan from
//!   ROS 2, mapped into the project's conventions and published on the bus as `JointState`
//!   (on each flipper-position message, with the latest track speeds and the wheel angles
//!   integrated from them, [`crate::wheel_angles`]; the flipper speeds, which ROSI does not
//!   report, stay zero), `Imu`, `PointCloud` and
//!   `LaserScan`, stamped on the bus clock at the time of their headers' stamps where these
//!   are on this machine's wall clock, else at reception ([`crate::stamp`]; the topic's
//!   choice is logged once, and a message more than a second old on arrival is counted
//!   late). A message that does not decode or does not fit the profile is counted
//!   ([`BridgeStats`]) and dropped with a log line naming the topic.
//! - **commands**: `FlipperCommand` and `TractionCommand` from the bus, each through its
//!   [`Watchdog`] (fed by the bus `JointState` and by the commands) and the profile's
//!   [`Limits`], then mapped to raw speeds and published. While a watchdog stops, zero speeds
//!   are sent at once and then every [`ZERO_REPEAT`]; its reason is logged when it changes.
//!
//! [`Bridge::shutdown`] sends zero speeds before it returns. DDS discovery takes seconds and
//! volatile topics lose what was sent before a match: the robot simply sees zeros first.

use crate::mapping::{self, MappingError};
use crate::msg::RosMessage;
use crate::msg::rosi_interfaces::RosiJointArray;
use crate::msg::sensor_msgs::{Imu, LaserScan, PointCloud2};
use crate::msg::std_msgs::Header;
use crate::profile::{Distribution, JointMap, Profile, Reliability, TopicQos};
use crate::safety::{Limited, Limits};
use crate::stamp::{Decision, Reception, Stamped};
use crate::telemetry::Telemetry;
use crate::watchdog::{Gate, Watchdog};
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher,
    QosProfile, ReadError, Subscription,
};
use rosi_bus::{Bus, BusError, FlipperCommand, JointState, TractionCommand, Waiter};
use serde::de::DeserializeOwned;
use std::fmt::Display;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use thiserror::Error;

/// How often zero speeds are repeated while a watchdog stops the commands.
pub const ZERO_REPEAT: Duration = Duration::from_millis(25);
/// The command thread's tick: the latency of a watchdog stop beyond its timeout.
const COMMAND_TICK: Duration = Duration::from_millis(2);
/// How long the telemetry thread blocks before it looks at the stop flag.
const TELEMETRY_TICK: Duration = Duration::from_millis(20);
/// How long [`Bridge::start`] waits for its threads to open the bus.
const START_TIMEOUT: Duration = Duration::from_secs(10);

/// Why the bridge could not start or stopped.
#[derive(Debug, Error)]
pub enum BridgeError {
    /// The profile asks for another ROS 2 distribution than this build speaks.
    #[error("profile asks for ROS 2 {profile:?}, but rosi-driver was built for {compiled}")]
    Distribution {
        /// The profile's distribution.
        profile: Distribution,
        /// The build's.
        compiled: String,
    },
    /// ros2-client refused to create the context, node, a topic or an endpoint.
    #[error("ROS 2: {0}")]
    Ros(String),
    /// The bus failed.
    #[error(transparent)]
    Bus(#[from] BusError),
    /// A bridge thread could not be started or died.
    #[error("bridge thread: {0}")]
    Thread(String),
}

fn ros_error(what: &str, e: impl std::fmt::Debug) -> BridgeError {
    BridgeError::Ros(format!("{what}: {e:?}"))
}

/// Counters of one subscribed topic.
#[derive(Debug, Default)]
pub struct TopicStats {
    /// Messages taken from DDS (good or bad).
    pub received: AtomicU64,
    /// Messages dropped: undecodable, or not fitting the profile or the bus.
    pub dropped: AtomicU64,
    /// Messages stamped by their headers more than [`crate::stamp::MAX_AGE_S`] before their
    /// reception (forwarded, with that stamp).
    pub late: AtomicU64,
}

/// What the bridge has done so far; shared with its threads, read at any time.
#[derive(Debug, Default)]
pub struct BridgeStats {
    /// `topics.arms_joints_position`.
    pub arms_joints_position: TopicStats,
    /// `topics.traction_joints_velocity`.
    pub traction_joints_velocity: TopicStats,
    /// `topics.imu`.
    pub imu: TopicStats,
    /// `topics.point_cloud`.
    pub point_cloud: TopicStats,
    /// `topics.laser_scan`.
    pub laser_scan: TopicStats,
    /// Flipper commands sent that passed the watchdog (possibly limited).
    pub flipper_commands: AtomicU64,
    /// Traction commands sent that passed the watchdog (possibly limited).
    pub traction_commands: AtomicU64,
    /// Zero-speed commands sent by a stopped watchdog or at shutdown (either stream).
    pub zero_commands: AtomicU64,
    /// Commands that the limits changed.
    pub limited_commands: AtomicU64,
}

/// One line `stats: KEY=VALUE ...`: received, dropped and late messages per subscribed topic,
/// then the command counters (what a run prints when it ends).
impl std::fmt::Display for BridgeStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let topics = [
            ("arms_joints_position", &self.arms_joints_position),
            ("traction_joints_velocity", &self.traction_joints_velocity),
            ("imu", &self.imu),
            ("point_cloud", &self.point_cloud),
            ("laser_scan", &self.laser_scan),
        ];
        write!(f, "stats:")?;
        for (name, t) in topics {
            write!(
                f,
                " {name}.received={} {name}.dropped={} {name}.late={}",
                t.received.load(Ordering::Relaxed),
                t.dropped.load(Ordering::Relaxed),
                t.late.load(Ordering::Relaxed)
            )?;
        }
        write!(
            f,
            " flipper_commands={} traction_commands={} zero_commands={} limited_commands={}",
            self.flipper_commands.load(Ordering::Relaxed),
            self.traction_commands.load(Ordering::Relaxed),
            self.zero_commands.load(Ordering::Relaxed),
            self.limited_commands.load(Ordering::Relaxed),
        )
    }
}

fn count(counter: &AtomicU64) -> u64 {
    counter.fetch_add(1, Ordering::Relaxed) + 1
}

/// A running bridge; [`shutdown`](Self::shutdown) stops it (dropping it stops it too, without
/// waiting for the zero speeds to be acknowledged).
pub struct Bridge {
    stop: Arc<AtomicBool>,
    stats: Arc<BridgeStats>,
    threads: Vec<(&'static str, JoinHandle<Result<(), BridgeError>>)>,
    spinner: Option<JoinHandle<()>>,
    node: Option<Node>,
}

impl std::fmt::Debug for Bridge {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bridge")
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

/// The ros2-client QoS of a profile entry (volatile, keep-last).
pub(crate) fn qos(entry: TopicQos) -> QosProfile {
    let base = QosProfile::subscription_default()
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: entry.depth });
    match entry.reliability {
        Reliability::BestEffort => base.reliability_best_effort(),
        Reliability::Reliable => {
            base.reliability_reliable(WhenFull::Wait(Duration::from_millis(5)))
        }
    }
}

/// A subscription to `topic` of type `T` on `node`.
pub(crate) fn subscription<T: RosMessage + 'static>(
    node: &mut Node,
    topic: &str,
    qos: &QosProfile,
) -> Result<Subscription<T>, BridgeError> {
    let def = T::DEFINITION;
    let name = Name::parse(topic).map_err(|e| ros_error(topic, e))?;
    let topic_handle = node
        .create_topic(&name, MessageTypeName::new(def.package, def.name), qos)
        .map_err(|e| ros_error(topic, e))?;
    node.create_subscription(&topic_handle, Some(qos.clone()))
        .map_err(|e| ros_error(topic, e))
}

/// A publisher on `topic` of type `T` on `node`.
pub(crate) fn publisher<T: RosMessage>(
    node: &mut Node,
    topic: &str,
    qos: &QosProfile,
) -> Result<Publisher<T>, BridgeError> {
    let def = T::DEFINITION;
    let name = Name::parse(topic).map_err(|e| ros_error(topic, e))?;
    let topic_handle = node
        .create_topic(&name, MessageTypeName::new(def.package, def.name), qos)
        .map_err(|e| ros_error(topic, e))?;
    node.create_publisher(&topic_handle, Some(qos.clone()))
        .map_err(|e| ros_error(topic, e))
}

/// A ROS 2 node `name` (in the profile's namespace, on its DDS domain) with its spinner
/// running on a thread of its own (needed for discovery); the spinner ends when the node is
/// dropped.
pub(crate) fn ros_node(
    profile: &Profile,
    name: &str,
) -> Result<(Node, JoinHandle<()>), BridgeError> {
    let context = Context::with_options(ContextOptions::new().domain_id(profile.ros.domain_id))
        .map_err(|e| ros_error("context", e))?;
    let node_name =
        NodeName::new(&profile.ros.namespace, name).map_err(|e| ros_error("node name", e))?;
    let mut node = context
        .new_node(node_name, NodeOptions::new().enable_rosout(false))
        .map_err(|e| ros_error("node", e))?;
    let spinner = node.spinner().map_err(|e| ros_error("spinner", e))?;
    let spinner = std::thread::Builder::new()
        .name(format!("{name}-spinner"))
        .spawn(move || {
            if let Err(e) = futures::executor::block_on(spinner.spin()) {
                log::error!("ROS 2 spinner stopped: {e:?}");
            }
        })
        .map_err(|e| BridgeError::Thread(e.to_string()))?;
    Ok((node, spinner))
}

impl Bridge {
    /// Starts the bridge for `profile`, on the bus under `bus_prefix`.
    pub fn start(profile: &Profile, bus_prefix: &str) -> Result<Bridge, BridgeError> {
        let compiled = Distribution::compiled();
        if compiled != Some(profile.ros.distribution) {
            return Err(BridgeError::Distribution {
                profile: profile.ros.distribution,
                compiled: ros2_client::COMPILED_ROS_DISTRO.to_string(),
            });
        }
        let (mut node, spinner) = ros_node(profile, &profile.ros.node_name)?;
        let t = &profile.topics;
        let sensor = qos(profile.qos.sensor);
        let command = qos(profile.qos.command);
        let telemetry = TelemetryIn {
            arms: subscription(&mut node, &t.arms_joints_position, &sensor)?,
            traction: subscription(&mut node, &t.traction_joints_velocity, &sensor)?,
            imu: subscription(&mut node, &t.imu, &sensor)?,
            cloud: subscription(&mut node, &t.point_cloud, &sensor)?,
            scan: subscription(&mut node, &t.laser_scan, &sensor)?,
            profile: profile.clone(),
        };
        let commands = CommandsOut {
            arms: publisher(&mut node, &t.arms_speed, &command)?,
            traction: publisher(&mut node, &t.traction_speed, &command)?,
            profile: profile.clone(),
        };

        let stop = Arc::new(AtomicBool::new(false));
        let stats = Arc::new(BridgeStats::default());
        let (ready_tx, ready_rx) = mpsc::channel();
        let mut bridge = Bridge {
            stop: Arc::clone(&stop),
            stats: Arc::clone(&stats),
            threads: Vec::new(),
            spinner: Some(spinner),
            node: None,
        };
        let spawn = |name: &'static str,
                     body: Box<dyn FnOnce(Bus) -> Result<(), BridgeError> + Send>|
         -> Result<JoinHandle<Result<(), BridgeError>>, BridgeError> {
            let (prefix, ready) = (bus_prefix.to_owned(), ready_tx.clone());
            std::thread::Builder::new()
                .name(format!("rosi-driver-{name}"))
                .spawn(move || {
                    let bus = match Bus::open(&prefix, &format!("driver-{name}")) {
                        Ok(bus) => bus,
                        Err(e) => {
                            let text = e.to_string();
                            let _ = ready.send(Err(text));
                            return Err(e.into());
                        }
                    };
                    let _ = ready.send(Ok(()));
                    body(bus)
                })
                .map_err(|e| BridgeError::Thread(e.to_string()))
        };
        let (s, st) = (Arc::clone(&stop), Arc::clone(&stats));
        let handle = spawn(
            "telemetry",
            Box::new(move |bus| telemetry.run(&bus, &s, &st)),
        )?;
        bridge.threads.push(("telemetry", handle));
        let (s, st) = (Arc::clone(&stop), Arc::clone(&stats));
        let handle = spawn("commands", Box::new(move |bus| commands.run(&bus, &s, &st)))?;
        bridge.threads.push(("commands", handle));
        bridge.node = Some(node);
        for _ in 0..bridge.threads.len() {
            match ready_rx.recv_timeout(START_TIMEOUT) {
                Ok(Ok(())) => {}
                Ok(Err(e)) => return Err(BridgeError::Thread(format!("bus: {e}"))),
                Err(e) => return Err(BridgeError::Thread(format!("start-up: {e}"))),
            }
        }
        Ok(bridge)
    }

    /// The counters.
    pub fn stats(&self) -> &Arc<BridgeStats> {
        &self.stats
    }

    /// Stops the bridge: the command thread sends zero speeds, then every thread ends.
    pub fn shutdown(mut self) -> Result<(), BridgeError> {
        self.stop_threads()
    }

    fn stop_threads(&mut self) -> Result<(), BridgeError> {
        self.stop.store(true, Ordering::SeqCst);
        let mut result = Ok(());
        for (name, handle) in self.threads.drain(..) {
            let outcome = handle
                .join()
                .map_err(|_| BridgeError::Thread(format!("{name} panicked")))
                .and_then(|r| r);
            if let Err(e) = outcome {
                log::error!("rosi-driver {name} thread: {e}");
                result = result.and(Err(e));
            }
        }
        // Dropping the node stops its spinner.
        drop(self.node.take());
        if let Some(spinner) = self.spinner.take() {
            let _ = spinner.join();
        }
        result
    }
}

impl Drop for Bridge {
    fn drop(&mut self) {
        if !self.threads.is_empty() {
            let _ = self.stop_threads();
        }
    }
}

/// Warns, the first time only (`warned`), that the messages on `topic`, of `size` `what`s,
/// keep every `every`-th to fit the bus (nothing when `every` is 1).
fn warn_thinned(warned: &mut bool, topic: &str, size: usize, what: &str, every: usize) {
    if every > 1 && !std::mem::replace(warned, true) {
        log::warn!(
            "{topic}: messages of {size} {what}s, more than the bus holds: one {what} in \
             {every} kept (this warning is not repeated)"
        );
    }
}

/// A subscribed topic, for the log and the counters.
#[derive(Clone, Copy)]
struct TopicIn<'a> {
    name: &'a str,
    stats: &'a TopicStats,
    /// The age beyond which its data holds the robot (flipper positions and IMU).
    fresh_within: Option<Duration>,
}

impl<'a> TopicIn<'a> {
    fn new(name: &'a str, stats: &'a TopicStats, fresh_within: Option<Duration>) -> Self {
        Self {
            name,
            stats,
            fresh_within,
        }
    }
}

/// Logs the decision of `topic`'s stamps between its headers and its reception if `stamped`
/// made it (a warning where its first message arrived too old for the controller), and
/// counts and logs `stamped` if it is late (the first ten, then every hundredth).
fn note_stamp(topic: &TopicIn<'_>, stamped: Stamped) {
    let name = topic.name;
    match stamped.decision {
        Some(Decision::Header { age_s }) => {
            log::info!(
                "{name}: stamped by its headers (on this machine's wall clock; the first was \
                 {:.1} ms old on arrival)",
                age_s * 1e3
            );
            if let Some(fresh) = topic.fresh_within.filter(|f| age_s > f.as_secs_f64()) {
                log::warn!(
                    "{name}: its first message was {:.1} ms old on arrival, more than the \
                     {} ms after which the robot is held for stale telemetry: if the \
                     robot's clock differs from this machine's, synchronise them, or stamp at \
                     reception (`[stamps] source = \"reception\"` in the profile)",
                    age_s * 1e3,
                    fresh.as_millis()
                );
            }
        }
        Some(Decision::Reception { age_s }) => {
            let off = age_s.map_or_else(
                || "not a valid time".to_owned(),
                |age| format!("{age:.3} s behind the wall clock"),
            );
            log::warn!(
                "{name}: stamped at reception: its header stamps are on another clock ({off}: \
                 simulated time, a computer not synchronised with this one, or no stamps)"
            );
        }
        None => {}
    }
    if let Some(age_s) = stamped.late_by_s {
        let n = count(&topic.stats.late);
        if n <= 10 || n.is_multiple_of(100) {
            log::warn!(
                "late message on {name}: stamped {age_s:.3} s before its reception (a lagging \
                 link, or the wall clock stepped; {n} late on this topic)"
            );
        }
    }
}

/// Counts a dropped message and logs it (the first ten, then every hundredth).
fn drop_message(topic: &str, stats: &TopicStats, reason: &dyn Display) {
    let n = count(&stats.dropped);
    if n <= 10 || n.is_multiple_of(100) {
        log::warn!("dropped message on {topic}: {reason} ({n} dropped on this topic)");
    }
}

/// Takes every queued message of `sub` (mio registrations are edge triggered), passing each
/// good one to `handle`; an undecodable message or a handler error drops the message. Any
/// other read error ends this round (it is logged; the next wake-up tries again).
pub(crate) fn drain<T, E: Display>(
    sub: &Subscription<T>,
    topic: &str,
    stats: &TopicStats,
    mut handle: impl FnMut(T) -> Result<(), E>,
) where
    T: DeserializeOwned + 'static,
{
    loop {
        match sub.take() {
            Ok(None) => return,
            Ok(Some((msg, _info))) => {
                count(&stats.received);
                if let Err(e) = handle(msg) {
                    drop_message(topic, stats, &e);
                }
            }
            Err(e @ ReadError::Deserialization { .. }) => {
                count(&stats.received);
                drop_message(topic, stats, &e);
            }
            Err(e) => {
                log::warn!("cannot read {topic}: {e}");
                return;
            }
        }
    }
}

/// Why a message could not go on the bus.
#[derive(Debug, Error)]
enum InError {
    #[error(transparent)]
    Mapping(#[from] MappingError),
    #[error(transparent)]
    Bus(#[from] BusError),
}

struct TelemetryIn {
    arms: Subscription<RosiJointArray>,
    traction: Subscription<RosiJointArray>,
    imu: Subscription<Imu>,
    cloud: Subscription<PointCloud2>,
    scan: Subscription<LaserScan>,
    profile: Profile,
}

impl TelemetryIn {
    fn run(mut self, bus: &Bus, stop: &AtomicBool, stats: &BridgeStats) -> Result<(), BridgeError> {
        let mut joints_out = bus.publisher::<JointState>()?;
        let mut imu_out = bus.publisher::<rosi_bus::Imu>()?;
        let mut cloud_out = bus.publisher::<rosi_bus::PointCloud>()?;
        let mut scan_out = bus.publisher::<rosi_bus::LaserScan>()?;
        let mut poll = Poll::new().map_err(|e| BridgeError::Thread(e.to_string()))?;
        let registry = poll.registry();
        let register = |r: std::io::Result<()>| r.map_err(|e| BridgeError::Thread(e.to_string()));
        register(registry.register(&mut self.arms, Token(0), Interest::READABLE))?;
        register(registry.register(&mut self.traction, Token(1), Interest::READABLE))?;
        register(registry.register(&mut self.imu, Token(2), Interest::READABLE))?;
        register(registry.register(&mut self.cloud, Token(3), Interest::READABLE))?;
        register(registry.register(&mut self.scan, Token(4), Interest::READABLE))?;
        let mut events = Events::with_capacity(16);
        let t = &self.profile.topics;
        let mut telemetry = Telemetry::new(self.profile.joints, self.profile.stamps);
        let (mut cloud_thinned, mut scan_thinned) = (false, false);
        // The controller and the watchdog hold the robot on flipper positions or IMU data
        // older than the watchdog's timeout.
        let fresh = Some(self.profile.watchdog_timeout);
        let traction = TopicIn::new(
            &t.traction_joints_velocity,
            &stats.traction_joints_velocity,
            None,
        );
        let arms = TopicIn::new(&t.arms_joints_position, &stats.arms_joints_position, fresh);
        let imu = TopicIn::new(&t.imu, &stats.imu, fresh);
        let cloud = TopicIn::new(&t.point_cloud, &stats.point_cloud, None);
        let scan = TopicIn::new(&t.laser_scan, &stats.laser_scan, None);
        while !stop.load(Ordering::SeqCst) {
            if let Err(e) = poll.poll(&mut events, Some(TELEMETRY_TICK))
                && e.kind() != std::io::ErrorKind::Interrupted
            {
                return Err(BridgeError::Thread(format!("poll: {e}")));
            }
            drain(&self.traction, traction.name, traction.stats, |msg| {
                note_stamp(&traction, telemetry.traction(&msg, Reception::now())?);
                Ok::<(), InError>(())
            });
            drain(&self.arms, arms.name, arms.stats, |msg| {
                let (state, stamped) = telemetry.arms(&msg, Reception::now())?;
                note_stamp(&arms, stamped);
                joints_out.publish(&state)?;
                Ok::<(), InError>(())
            });
            drain(&self.imu, imu.name, imu.stats, |msg| {
                let (bus_imu, stamped) = telemetry.imu(&msg, Reception::now())?;
                note_stamp(&imu, stamped);
                imu_out.publish(&bus_imu)?;
                Ok::<(), InError>(())
            });
            drain(&self.cloud, cloud.name, cloud.stats, |msg| {
                let mut loan = cloud_out.loan()?;
                let (every, stamped) = telemetry.point_cloud(&msg, Reception::now(), &mut loan)?;
                note_stamp(&cloud, stamped);
                let points = msg.width as usize * msg.height as usize;
                warn_thinned(&mut cloud_thinned, cloud.name, points, "point", every);
                loan.send()?;
                Ok::<(), InError>(())
            });
            drain(&self.scan, scan.name, scan.stats, |msg| {
                let mut loan = scan_out.loan()?;
                let (every, stamped) = telemetry.laser_scan(&msg, Reception::now(), &mut loan)?;
                note_stamp(&scan, stamped);
                warn_thinned(
                    &mut scan_thinned,
                    scan.name,
                    msg.ranges.len(),
                    "beam",
                    every,
                );
                loan.send()?;
                Ok::<(), InError>(())
            });
        }
        Ok(())
    }
}

/// One outgoing command stream with its watchdog.
struct Stream {
    name: &'static str,
    watchdog: Watchdog,
    gate: Option<Gate>,
    pending: Option<[f64; 4]>,
    last_zero: Option<Instant>,
}

impl Stream {
    fn new(name: &'static str, timeout: Duration) -> Self {
        Self {
            name,
            watchdog: Watchdog::new(timeout),
            gate: None,
            pending: None,
            last_zero: None,
        }
    }

    /// What to send now: `Some(speeds)` of a command passing the watchdog, `Some(zeros)` when
    /// stopped and a zero is due, `None` otherwise. Logs watchdog changes.
    fn due(&mut self, now: Instant) -> Option<(bool, [f64; 4])> {
        let gate = self.watchdog.check(now);
        if self.gate != Some(gate) {
            match gate {
                Gate::Pass => {
                    log::info!("{} commands resume: fresh telemetry and command", self.name)
                }
                Gate::Stop(reason) if !matches!(self.gate, Some(Gate::Stop(_))) => {
                    log::warn!("{} speeds held at zero: {reason}", self.name);
                }
                Gate::Stop(_) => {}
            }
        }
        let entered_stop =
            matches!(gate, Gate::Stop(_)) && !matches!(self.gate, Some(Gate::Stop(_)));
        self.gate = Some(gate);
        match gate {
            Gate::Pass => {
                self.last_zero = None;
                self.pending.take().map(|s| (false, s))
            }
            Gate::Stop(_) => {
                self.pending = None;
                let due = entered_stop || self.last_zero.is_none_or(|t| now - t >= ZERO_REPEAT);
                due.then(|| {
                    self.last_zero = Some(now);
                    (true, [0.0; 4])
                })
            }
        }
    }
}

struct CommandsOut {
    arms: Publisher<RosiJointArray>,
    traction: Publisher<RosiJointArray>,
    profile: Profile,
}

impl CommandsOut {
    fn send(
        &self,
        publisher: &Publisher<RosiJointArray>,
        maps: &[JointMap; 4],
        speed: [f64; 4],
        topic: &str,
    ) {
        let msg = mapping::speeds_to_raw(speed, maps, Header::now(""));
        if let Err(e) = publisher.publish(msg) {
            log::warn!("cannot publish on {topic}: {e:?}");
        }
    }

    fn run(self, bus: &Bus, stop: &AtomicBool, stats: &BridgeStats) -> Result<(), BridgeError> {
        let mut flipper_in = bus.subscriber::<FlipperCommand>()?;
        let mut traction_in = bus.subscriber::<TractionCommand>()?;
        let mut joints_in = bus.subscriber::<JointState>()?;
        let waiter = Waiter::new()?;
        let p = &self.profile;
        let limits: Limits = p.limits;
        let horizon = p.watchdog_timeout;
        let mut flippers = Stream::new("flipper", horizon);
        let mut wheels = Stream::new("traction", horizon);
        let mut angles = [f64::NAN; 4];
        while !stop.load(Ordering::SeqCst) {
            waiter.wait(&[&flipper_in, &traction_in, &joints_in], COMMAND_TICK)?;
            let now = Instant::now();
            if let Some(js) = joints_in.receive_latest()? {
                angles = js.flippers.position;
                flippers.watchdog.telemetry(now);
                wheels.watchdog.telemetry(now);
            }
            if let Some(cmd) = flipper_in.receive_latest()? {
                flippers.watchdog.command(now);
                flippers.pending = Some(cmd.speed);
            }
            if let Some(cmd) = traction_in.receive_latest()? {
                wheels.watchdog.command(now);
                wheels.pending = Some(cmd.speed);
            }
            if let Some((zero, speed)) = flippers.due(now) {
                let out = if zero {
                    unlimited(speed)
                } else {
                    limits.flipper_speeds(speed, angles, horizon)
                };
                self.record(stats, zero, out, &stats.flipper_commands);
                self.send(
                    &self.arms,
                    &p.joints.flippers,
                    out.speed,
                    &p.topics.arms_speed,
                );
            }
            if let Some((zero, speed)) = wheels.due(now) {
                let out = if zero {
                    unlimited(speed)
                } else {
                    limits.wheel_speeds(speed)
                };
                self.record(stats, zero, out, &stats.traction_commands);
                self.send(
                    &self.traction,
                    &p.joints.wheels,
                    out.speed,
                    &p.topics.traction_speed,
                );
            }
        }
        // Leave the robot standing: zero speeds on both streams.
        self.send(
            &self.arms,
            &p.joints.flippers,
            [0.0; 4],
            &p.topics.arms_speed,
        );
        self.send(
            &self.traction,
            &p.joints.wheels,
            [0.0; 4],
            &p.topics.traction_speed,
        );
        stats.zero_commands.fetch_add(2, Ordering::Relaxed);
        log::info!("rosi-driver stopped: zero speeds sent");
        Ok(())
    }

    fn record(&self, stats: &BridgeStats, zero: bool, out: Limited, sent: &AtomicU64) {
        if zero {
            count(&stats.zero_commands);
        } else {
            count(sent);
            if out.limited {
                count(&stats.limited_commands);
            }
        }
    }
}

fn unlimited(speed: [f64; 4]) -> Limited {
    Limited {
        speed,
        limited: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stopped_stream_sends_zeros_at_once_then_every_repeat() {
        let t0 = Instant::now();
        let mut s = Stream::new("flipper", Duration::from_millis(100));
        assert_eq!(s.due(t0), Some((true, [0.0; 4])));
        assert_eq!(s.due(t0 + Duration::from_millis(10)), None);
        assert_eq!(s.due(t0 + ZERO_REPEAT), Some((true, [0.0; 4])));
        s.watchdog.telemetry(t0 + ZERO_REPEAT);
        s.watchdog.command(t0 + ZERO_REPEAT);
        s.pending = Some([0.1; 4]);
        let t1 = t0 + ZERO_REPEAT + Duration::from_millis(1);
        assert_eq!(s.due(t1), Some((false, [0.1; 4])));
        assert_eq!(s.due(t1), None, "a command is sent once");
        // Stale: zeros at once, the pending command is discarded.
        s.pending = Some([0.2; 4]);
        let t2 = t1 + Duration::from_millis(101);
        assert_eq!(s.due(t2), Some((true, [0.0; 4])));
        assert_eq!(s.pending, None);
    }

    #[test]
    fn qos_follows_the_profile() {
        let best = qos(TopicQos {
            reliability: Reliability::BestEffort,
            depth: 3,
        });
        assert_eq!(best.reliability, ros2_client::qos::Reliability::BestEffort);
        assert_eq!(best.history, History::KeepLast { depth: 3 });
        let reliable = qos(TopicQos {
            reliability: Reliability::Reliable,
            depth: 1,
        });
        assert!(matches!(
            reliable.reliability,
            ros2_client::qos::Reliability::Reliable { .. }
        ));
    }
}
