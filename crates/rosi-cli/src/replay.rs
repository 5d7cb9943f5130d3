//! `rosi-cli replay`: the recorded sensor topics of a bag back onto the bus, with their
//! recorded timing, and the controller node on them as in `sim`; when the bag holds VLP-16
//! clouds, the odometry node too, as in `sim --odom` (a lock-step participant, evaluated
//! against the recorded ground truth if there is one); `--compare` sets what it recomputes
//! against what the bag recorded.
//!
//! The replay node is the owner of the lock-step clock. It ticks every control period from the
//! bag's first `/clock` message (or in a bag without a clock its first input) until its last
//! one; before each tick it publishes every recorded input (joints, IMU, ground truth, point cloud,
//! laser scan) logged at or before the tick's time, in file order, then ticks; the controller
//! answers the tick as in `sim`, and the odometry registers the clouds published before it.
//! `--fast` ticks as fast as the participants answer, `--rate X` paces the ticks at X times
//! the recorded speed. Either way the run is deterministic: the same bag gives the same
//! commands and odometry, and a bag of `rosi-cli sim` gives back its own bit for bit.
//!
//! Times are rebased so that the first tick is at 0 (as in `sim`, whose bags are unchanged by
//! it); recomputed outputs are matched to recorded ones by stamp. A bag whose tick times stop
//! for longer than [`MAX_GAP_S`] (its clock jumped) is refused: [`ReplayError::ClockGap`].
//!
//! A bag recorded from the robot's own topics (`ros2 bag record` on the robot) is read through
//! the robot's profile, as the bridge reads them live ([`robot`]).
//!
//! Before the first tick the replay needs the bag's run description (a metadata record),
//! its clock and which inputs it has: a finished bag's index gives them without
//! decompressing it ([`Bag::index`]); a bag without one (of a writer that wrote no message
//! indexes), or with a damaged one, is read through for them first. The inputs, and with
//! `--compare` the recorded outputs, are then read as the ticks reach them. So the replay
//! holds the bag's compressed bytes but not its decompressed inputs, which for VLP-16 clouds
//! are several times larger.

pub mod robot;

use crate::record::{RUN_METADATA, RecordedRun, Recording, RecordingError};
use crate::sim::controller::{self, ControllerCore, ControllerLog};
use crate::sim::odometry::{self, OdometryError, OdometryResult, OdometryThread};
pub use robot::Dropped;
use robot::{RobotInputs, RobotTopic, RobotTopics};
use rosi_bag::recorder::RecordSummary;
use rosi_bag::{Bag, BagError, BagMessage, BagTopic, ChannelInfo, check_channel};
use rosi_bus::{
    Bus, BusError, ClockOwner, ControllerStatus, FlipperCommand, GroundTruth, Imu, JointState,
    LaserScan, Odometry, PointCloud, Publisher, Subscriber, TractionCommand, unique_prefix,
};
use rosi_driver::{Profile, ProfileError};
use rosi_kinematics::RobotGeometry;
use rosi_pfc::ConfigError;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::{self, Receiver, Sender};
use std::thread::Scope;
use std::time::{Duration, Instant};

/// How long a node waits for its peer before the replay fails.
const BUS_TIMEOUT: Duration = Duration::from_secs(10);

/// The longest the replay's clock may go without a tick time from the bag, s: between two
/// `/clock` messages, or in a bag without a clock between two inputs. A running robot's
/// sensors do not stop for a minute; a longer gap is the bag's clock jumping (a robot whose
/// clock NTP sets after boot jumps by decades) or a paused recording, which a replay on a
/// uniform clock would tick through in full: a jump of decades is more ticks than memory
/// holds, and a paced replay would wait it out.
pub const MAX_GAP_S: f64 = 60.0;

/// How fast the ticks follow each other.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pacing {
    /// As fast as the participants answer.
    Fast,
    /// This many times the recorded speed (1: real time).
    Rate(f64),
}

/// What to replay and how.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayOptions {
    /// The bag.
    pub bag: PathBuf,
    /// The pacing.
    pub pacing: Pacing,
    /// Compare the recomputed outputs with the recorded ones.
    pub compare: bool,
    /// Record the replay into this bag.
    pub record: Option<PathBuf>,
    /// The run for a bag without a run description (a bag of ROS 2 tools, or one recorded from
    /// the robot's own topics; [`RecordedRun::live`]); `None`: the default run of
    /// `sim --scenario rail`. A bag with a description refuses it.
    pub run: Option<RecordedRun>,
    /// Run the odometry node on the recorded clouds, if the bag has any.
    pub odometry: bool,
    /// The robot profile through whose topics a bag recorded from the robot's own topics is
    /// read ([`robot`]; default: the shipped ROSI profile).
    pub profile: Option<PathBuf>,
}

impl ReplayOptions {
    /// Replays `bag` as fast as possible, without comparing or recording, with the odometry
    /// on its clouds.
    pub fn fast(bag: impl Into<PathBuf>) -> Self {
        Self {
            bag: bag.into(),
            pacing: Pacing::Fast,
            compare: false,
            record: None,
            run: None,
            odometry: true,
            profile: None,
        }
    }
}

/// Why a replay could not be carried out.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The bag is unreadable, or a message of it.
    #[error(transparent)]
    Bag(Box<BagError>),
    /// The bag's clock stops for longer than [`MAX_GAP_S`].
    #[error(
        "{path}: {what} stop for {gap_s:.3} s after {after_s:.3} s (the replay follows gaps \
         of at most {MAX_GAP_S} s): the bag's clock jumped, or its recording was paused"
    )]
    ClockGap {
        /// The bag.
        path: PathBuf,
        /// Whose log times stop: "the /clock messages" or "the inputs".
        what: &'static str,
        /// When the gap begins, s after the first tick.
        after_s: f64,
        /// How long it is, s.
        gap_s: f64,
    },
    /// The bag holds none of the topics the controller reads.
    #[error("{path}: nothing to replay: none of {topics} is in the bag")]
    NoInput {
        /// The bag.
        path: PathBuf,
        /// The input topics.
        topics: String,
    },
    /// The run description of the bag is unusable.
    #[error("{path}: run description: {reason}")]
    Description {
        /// The bag.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The controller refused its configuration.
    #[error("controller configuration: {0}")]
    Config(#[from] ConfigError),
    /// The robot profile is unusable.
    #[error(transparent)]
    Profile(#[from] ProfileError),
    /// The replay node's bus failed.
    #[error("replay node: {0}")]
    Bus(#[from] BusError),
    /// The controller node failed.
    #[error("controller node: {0}")]
    Controller(BusError),
    /// The controller thread panicked.
    #[error("the controller node panicked")]
    ControllerPanic,
    /// The thread that reads the recorded inputs (and decodes the clouds) panicked.
    #[error("the reader of the recorded inputs panicked")]
    ReaderPanic,
    /// The odometry node failed.
    #[error(transparent)]
    Odometry(#[from] OdometryError),
    /// The recording of the replay failed.
    #[error(transparent)]
    Recording(#[from] RecordingError),
}

impl From<BagError> for ReplayError {
    fn from(e: BagError) -> Self {
        Self::Bag(Box::new(e))
    }
}

/// The largest difference on one output topic.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicComparison {
    /// The bag topic.
    pub topic: &'static str,
    /// Messages recorded in the bag.
    pub recorded: u64,
    /// Messages recomputed by the replay.
    pub recomputed: u64,
    /// Recomputed messages with a recorded one of the same stamp.
    pub matched: u64,
    /// Largest absolute difference over every field of the matched messages (0 where both
    /// are NaN, infinite where one is).
    pub max_difference: f64,
    /// Matched messages that are not bit for bit identical.
    pub differing: u64,
}

impl TopicComparison {
    /// Every recorded message recomputed bit for bit, and nothing else.
    pub fn identical(&self) -> bool {
        self.differing == 0 && self.matched == self.recorded && self.matched == self.recomputed
    }
}

/// What a replay did.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayReport {
    /// The bag.
    pub bag: PathBuf,
    /// Ticks run.
    pub ticks: u64,
    /// Simulated (recorded) time replayed, s.
    pub duration_s: f64,
    /// Wall time, s.
    pub wall_s: f64,
    /// Messages published per input topic.
    pub published: BTreeMap<&'static str, u64>,
    /// The robot's topics read through its profile, each with the input topic it feeds
    /// (empty unless the bag was recorded from the robot's own topics).
    pub robot_topics: Vec<(String, &'static str)>,
    /// Messages of the robot's topics dropped, as the bridge would have dropped them.
    pub dropped: Vec<(String, Dropped)>,
    /// Input topics the bag lacks (the controller runs without them).
    pub missing: Vec<&'static str>,
    /// Topics of the bag neither replayed nor compared, with their types.
    pub ignored: Vec<(String, String)>,
    /// Per output topic, with `--compare`.
    pub comparisons: Vec<TopicComparison>,
    /// The controller's log.
    pub controller: ControllerLog,
    /// The odometry's figures against the recorded ground truth, if the odometry ran and the
    /// bag has ground truth.
    pub odometry: Option<OdometryResult>,
    /// The recording, with `--record`.
    pub recording: Option<RecordSummary>,
}

impl ReplayReport {
    /// Whether every compared topic came back bit for bit.
    pub fn identical(&self) -> bool {
        self.comparisons.iter().all(TopicComparison::identical)
    }
}

impl std::fmt::Display for ReplayReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "replayed {}: {} ticks, {:.2} s recorded in {:.2} s wall ({:.1}x real time)",
            self.bag.display(),
            self.ticks,
            self.duration_s,
            self.wall_s,
            self.duration_s / self.wall_s.max(1e-9)
        )?;
        for (topic, n) in &self.published {
            writeln!(f, "  published {topic:40} {n:>7}")?;
        }
        for (topic, input) in &self.robot_topics {
            writeln!(
                f,
                "  robot     {topic} -> {input} (read through the profile)"
            )?;
        }
        for (topic, d) in &self.dropped {
            writeln!(
                f,
                "  dropped   {topic:40} {:>7} (the first: {})",
                d.count, d.first_reason
            )?;
        }
        for topic in &self.missing {
            writeln!(f, "  missing   {topic} (not in the bag)")?;
        }
        for (topic, type_name) in &self.ignored {
            writeln!(f, "  ignored   {topic} ({type_name})")?;
        }
        for c in &self.comparisons {
            writeln!(
                f,
                "  compare   {:40} max difference {:e} over {} matched ({} recorded, {} recomputed, {} not bit-exact){}",
                c.topic,
                c.max_difference,
                c.matched,
                c.recorded,
                c.recomputed,
                c.differing,
                if c.identical() { "" } else { "  DIFFERS" }
            )?;
        }
        if let Some(o) = &self.odometry {
            write!(f, "{}", o.summary())?;
        }
        if let Some(r) = &self.recording {
            write!(f, "{r}")?;
        }
        Ok(())
    }
}

/// The publishers of the input topics.
struct Inputs {
    joints: Publisher<JointState>,
    imu: Publisher<Imu>,
    truth: Publisher<GroundTruth>,
    cloud: Publisher<PointCloud>,
    scan: Publisher<LaserScan>,
    published: BTreeMap<&'static str, u64>,
    /// The robot's topics on their way to the bus, for a bag recorded from them.
    robot: Option<RobotInputs>,
}

/// The input topics, bag names.
const INPUT_TOPICS: [&str; 5] = [
    JointState::ROS_TOPIC,
    Imu::ROS_TOPIC,
    GroundTruth::ROS_TOPIC,
    PointCloud::ROS_TOPIC,
    LaserScan::ROS_TOPIC,
];

/// Decodes `msg` into `out`, its stamp rebased by `offset` ns.
fn decode_rebased<T: BagTopic>(msg: &BagMessage, offset: u64, out: &mut T) -> Result<(), BagError> {
    msg.decode_into(out)?;
    let header = out.header_mut();
    header.stamp_ns = header.stamp_ns.saturating_sub(offset);
    Ok(())
}

/// Decodes `msg` into a loaned sample of `publisher`, rebased by `offset` ns, and sends it.
fn publish<T: BagTopic>(
    publisher: &mut Publisher<T>,
    msg: &BagMessage,
    offset: u64,
) -> Result<(), ReplayError> {
    let mut loan = publisher.loan()?;
    decode_rebased(msg, offset, &mut *loan)?;
    loan.send()?;
    Ok(())
}

/// A message of the bag as the replay uses it: an input to publish (a cloud comes decoded and
/// rebased), one of the robot's topics to read through its profile, or a recorded output to
/// compare.
enum Recorded {
    Input(BagMessage),
    Cloud(Box<PointCloud>),
    Robot(RobotTopic, BagMessage),
    Output(BagMessage),
}

/// Where the replay takes a bag's input messages.
enum Route {
    /// A bus input (its bag topic).
    Bus(&'static str),
    /// One of the robot's topics.
    Robot(RobotTopic),
}

/// How the replay takes a bag's messages: as bus inputs, and for a bag recorded from the
/// robot's own topics (`robot`) those topics through its profile.
struct Routes {
    robot: Option<RobotTopics>,
}

impl Routes {
    /// The input that `channel` is, its type checked; `None` if it is none.
    fn route(&self, channel: &ChannelInfo) -> Result<Option<Route>, BagError> {
        if let Some(topics) = &self.robot {
            if let Some(topic) = topics.topic(channel) {
                return Ok(Some(Route::Robot(topic)));
            }
            if topics.is_profile_topic(&channel.topic) {
                return Ok(None);
            }
        }
        Ok(Inputs::input_topic(channel)?.map(Route::Bus))
    }
}

/// Messages read ahead of the one being used: about a second of a bag's 20 Hz joints, IMU
/// and ground truth, with the clouds among them.
const READ_AHEAD: usize = 64;

/// The recorded inputs (and outputs, if asked for) in file order, read from the bag as the
/// replay reaches them, not collected before the first tick (decompressed, a bag of VLP-16
/// clouds is several times its size). A thread of their own reads them and decodes the
/// clouds, so decoding a revolution (about half a millisecond) overlaps the participants'
/// work on the previous tick instead of adding to it; what is published, and in which order,
/// is unchanged.
struct Reader {
    /// Messages with their log times (ns); `None` after the last.
    read: Receiver<Result<Option<(u64, Recorded)>, BagError>>,
    /// The next message, read but not yet due.
    pending: Option<(u64, Recorded)>,
    /// Whether the reader has sent its last message.
    finished: bool,
    /// Clouds published, for the reader to fill again.
    spare: Sender<Box<PointCloud>>,
    /// The rebasing of the inputs' stamps, ns.
    offset: u64,
}

impl Reader {
    /// Starts reading the inputs of `bag`, and its recorded outputs if `outputs`, on a thread
    /// of `scope`, clouds rebased by `offset` ns; it stops after the last message, at the
    /// bag's first unreadable one, or when this is dropped.
    fn start<'scope>(
        scope: &'scope Scope<'scope, '_>,
        bag: &'scope Bag,
        routes: &'scope Routes,
        offset: u64,
        outputs: bool,
    ) -> Self {
        let (send, read) = mpsc::sync_channel(READ_AHEAD);
        let (spare, spares) = mpsc::channel::<Box<PointCloud>>();
        scope.spawn(move || {
            for msg in bag.messages() {
                let recorded = msg.and_then(|msg| {
                    let route = routes.route(&msg.channel)?;
                    let Some(route) = route else {
                        let output = outputs && is_output(&msg.channel);
                        return Ok(output.then_some((msg.log_time, Recorded::Output(msg))));
                    };
                    if let Route::Robot(topic) = route {
                        return Ok(Some((msg.log_time, Recorded::Robot(topic, msg))));
                    }
                    if !msg.is::<PointCloud>() {
                        return Ok(Some((msg.log_time, Recorded::Input(msg))));
                    }
                    let mut cloud = spares
                        .try_recv()
                        .unwrap_or_else(|_| PointCloud::new_boxed());
                    decode_rebased(&msg, offset, &mut *cloud)?;
                    Ok(Some((msg.log_time, Recorded::Cloud(cloud))))
                });
                let recorded = match recorded {
                    Ok(None) => continue,
                    recorded => recorded,
                };
                let failed = recorded.is_err();
                if send.send(recorded).is_err() || failed {
                    // The replay stopped early, or the bag cannot be read on.
                    return;
                }
            }
            let _ = send.send(Ok(None));
        });
        Self {
            read,
            pending: None,
            finished: false,
            spare,
            offset,
        }
    }

    /// The next message if it is logged at or before `time` (ns): in file order, so the
    /// replay stops at the first one logged later.
    fn next_due(&mut self, time: u64) -> Result<Option<Recorded>, ReplayError> {
        if self.pending.is_none() && !self.finished {
            self.pending = match self.read.recv() {
                Ok(recorded) => recorded?,
                Err(_) => return Err(ReplayError::ReaderPanic),
            };
            self.finished = self.pending.is_none();
        }
        Ok(match self.pending.take() {
            Some((log_time, recorded)) if log_time <= time => Some(recorded),
            not_due => {
                self.pending = not_due;
                None
            }
        })
    }

    /// Publishes the inputs logged up to `time` (ns) with `inputs` if given, and gives the
    /// recorded outputs among them to `outputs`.
    fn take_due(
        &mut self,
        time: u64,
        mut inputs: Option<&mut Inputs>,
        outputs: &mut Outputs,
    ) -> Result<(), ReplayError> {
        while let Some(recorded) = self.next_due(time)? {
            match (&recorded, inputs.as_deref_mut()) {
                (Recorded::Input(msg), Some(inputs)) => inputs.publish(msg, self.offset)?,
                (Recorded::Cloud(cloud), Some(inputs)) => inputs.publish_cloud(cloud)?,
                (Recorded::Robot(topic, msg), Some(inputs)) => {
                    inputs.publish_robot(*topic, msg, self.offset)?;
                }
                (Recorded::Output(msg), _) => outputs.offer(msg)?,
                (Recorded::Input(_) | Recorded::Cloud(_) | Recorded::Robot(..), None) => {}
            }
            if let Recorded::Cloud(cloud) = recorded {
                // The reader may have finished: then the cloud is not needed any more.
                let _ = self.spare.send(cloud);
            }
        }
        Ok(())
    }
}

impl Inputs {
    fn new(bus: &Bus) -> Result<Self, BusError> {
        Ok(Self {
            joints: bus.publisher()?,
            imu: bus.publisher()?,
            truth: bus.publisher()?,
            cloud: bus.publisher()?,
            scan: bus.publisher()?,
            published: BTreeMap::new(),
            robot: None,
        })
    }

    /// The input topic of `channel`, checked to have that topic's type; `None` if it is not an
    /// input topic.
    fn input_topic(channel: &ChannelInfo) -> Result<Option<&'static str>, BagError> {
        fn checked<T: BagTopic>(channel: &ChannelInfo) -> Result<Option<&'static str>, BagError> {
            check_channel::<T::Ros>(channel)?;
            Ok(Some(T::ROS_TOPIC))
        }
        match channel.topic.as_str() {
            JointState::ROS_TOPIC => checked::<JointState>(channel),
            Imu::ROS_TOPIC => checked::<Imu>(channel),
            GroundTruth::ROS_TOPIC => checked::<GroundTruth>(channel),
            PointCloud::ROS_TOPIC => checked::<PointCloud>(channel),
            LaserScan::ROS_TOPIC => checked::<LaserScan>(channel),
            _ => Ok(None),
        }
    }

    /// Publishes what the robot's message `msg` on `topic` becomes, rebased by `offset` ns.
    fn publish_robot(
        &mut self,
        topic: RobotTopic,
        msg: &BagMessage,
        offset: u64,
    ) -> Result<(), ReplayError> {
        let Some(mut robot) = self.robot.take() else {
            return Ok(());
        };
        let result = robot.publish(topic, msg, offset, self);
        self.robot = Some(robot);
        result
    }

    /// Publishes a decoded (and rebased) cloud.
    fn publish_cloud(&mut self, cloud: &PointCloud) -> Result<(), ReplayError> {
        self.cloud.publish(cloud)?;
        *self.published.entry(PointCloud::ROS_TOPIC).or_default() += 1;
        Ok(())
    }

    /// Publishes the input `msg` (not a cloud), rebased by `offset` ns.
    fn publish(&mut self, msg: &BagMessage, offset: u64) -> Result<(), ReplayError> {
        let topic = match msg.channel.topic.as_str() {
            JointState::ROS_TOPIC => {
                publish(&mut self.joints, msg, offset)?;
                JointState::ROS_TOPIC
            }
            Imu::ROS_TOPIC => {
                publish(&mut self.imu, msg, offset)?;
                Imu::ROS_TOPIC
            }
            GroundTruth::ROS_TOPIC => {
                publish(&mut self.truth, msg, offset)?;
                GroundTruth::ROS_TOPIC
            }
            _ => {
                publish(&mut self.scan, msg, offset)?;
                LaserScan::ROS_TOPIC
            }
        };
        *self.published.entry(topic).or_default() += 1;
        Ok(())
    }
}

/// An output topic the replay compares: its values as a flat list of numbers.
trait Output: BagTopic + Default + Copy {
    fn values(&self) -> Vec<f64>;
}

impl Output for FlipperCommand {
    fn values(&self) -> Vec<f64> {
        self.speed.to_vec()
    }
}

impl Output for TractionCommand {
    fn values(&self) -> Vec<f64> {
        self.speed.to_vec()
    }
}

impl Output for ControllerStatus {
    fn values(&self) -> Vec<f64> {
        let mut v = vec![
            f64::from(self.state_code),
            self.reference,
            self.output,
            self.predicted,
            self.error,
        ];
        v.extend(self.command);
        v
    }
}

impl Output for Odometry {
    fn values(&self) -> Vec<f64> {
        let mut v = self.pose.position.to_vec();
        v.extend(self.pose.orientation);
        v.extend(self.twist.linear);
        v.extend(self.twist.angular);
        v
    }
}

/// The difference of two values: 0 if they are the same bits or both NaN.
fn difference(a: f64, b: f64) -> f64 {
    if a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()) {
        0.0
    } else if a.is_nan() || b.is_nan() {
        f64::INFINITY
    } else {
        (a - b).abs()
    }
}

/// One output topic: the recorded and the recomputed values not yet matched, by stamp (ns, the
/// bag's), and the subscriber of the recomputed. A pair is compared when its second half
/// arrives, whichever it is: the recorded outputs are read as the replay goes, and may come
/// before or after the ticks that recompute them.
struct Compared<T: Output> {
    recorded: BTreeMap<u64, Vec<f64>>,
    recomputed: BTreeMap<u64, Vec<f64>>,
    subscriber: Subscriber<T>,
    result: TopicComparison,
}

impl<T: Output> Compared<T> {
    fn new(bus: &Bus) -> Result<Self, BusError> {
        Ok(Self {
            recorded: BTreeMap::new(),
            recomputed: BTreeMap::new(),
            subscriber: bus.subscriber()?,
            result: TopicComparison {
                topic: T::ROS_TOPIC,
                recorded: 0,
                recomputed: 0,
                matched: 0,
                max_difference: 0.0,
                differing: 0,
            },
        })
    }

    /// Takes `msg` if it is a recorded message of this topic.
    fn offer(&mut self, msg: &BagMessage) -> Result<bool, BagError> {
        if !msg.is::<T>() {
            return Ok(false);
        }
        let value: T = msg.decode()?;
        let stamp = value.header().stamp_ns;
        self.result.recorded += 1;
        match self.recomputed.remove(&stamp) {
            Some(recomputed) => self.compare(&recomputed, &value.values()),
            None => {
                self.recorded.insert(stamp, value.values());
            }
        }
        Ok(true)
    }

    /// Takes every recomputed message queued, rebased back by `offset` ns.
    fn compare_queued(&mut self, offset: u64) -> Result<(), BusError> {
        while let Some(msg) = self.subscriber.receive()? {
            self.result.recomputed += 1;
            let stamp = msg.header().stamp_ns + offset;
            match self.recorded.remove(&stamp) {
                Some(recorded) => self.compare(&msg.values(), &recorded),
                None => {
                    self.recomputed.insert(stamp, msg.values());
                }
            }
        }
        Ok(())
    }

    /// Compares a recomputed message with the recorded one of its stamp.
    fn compare(&mut self, values: &[f64], recorded: &[f64]) {
        self.result.matched += 1;
        let diff = if values.len() == recorded.len() {
            values
                .iter()
                .zip(recorded)
                .map(|(&a, &b)| difference(a, b))
                .fold(0.0, f64::max)
        } else {
            f64::INFINITY
        };
        if values
            .iter()
            .zip(recorded)
            .any(|(a, b)| a.to_bits() != b.to_bits())
        {
            self.result.differing += 1;
        }
        self.result.max_difference = self.result.max_difference.max(diff);
    }

    fn finish(self) -> TopicComparison {
        self.result
    }
}

/// The output topics.
struct Outputs {
    flippers: Compared<FlipperCommand>,
    traction: Compared<TractionCommand>,
    status: Compared<ControllerStatus>,
    odometry: Compared<Odometry>,
}

impl Outputs {
    fn new(bus: &Bus) -> Result<Self, BusError> {
        Ok(Self {
            flippers: Compared::new(bus)?,
            traction: Compared::new(bus)?,
            status: Compared::new(bus)?,
            odometry: Compared::new(bus)?,
        })
    }

    /// Keeps `msg` if it is a recorded output.
    fn offer(&mut self, msg: &BagMessage) -> Result<(), BagError> {
        let _kept = self.flippers.offer(msg)?
            || self.traction.offer(msg)?
            || self.status.offer(msg)?
            || self.odometry.offer(msg)?;
        Ok(())
    }

    fn compare_queued(&mut self, offset: u64) -> Result<(), BusError> {
        self.flippers.compare_queued(offset)?;
        self.traction.compare_queued(offset)?;
        self.status.compare_queued(offset)?;
        self.odometry.compare_queued(offset)
    }

    /// The comparisons; odometry only if it was recorded or recomputed.
    fn finish(self) -> Vec<TopicComparison> {
        let mut v = vec![
            self.flippers.finish(),
            self.traction.finish(),
            self.status.finish(),
        ];
        let odometry = self.odometry.finish();
        if odometry.recorded > 0 || odometry.recomputed > 0 {
            v.push(odometry);
        }
        v
    }
}

/// What the replay needs to know of a bag before its first tick, from its index or one pass
/// that keeps none of its messages.
struct Survey {
    /// Log times of the `/clock` messages, ns.
    clock: Vec<u64>,
    /// Every other topic with messages, by topic and type: its (first) channel of that type
    /// and their log times, ns.
    channels: BTreeMap<(String, String), (Arc<ChannelInfo>, Vec<u64>)>,
    /// The bag's run description, if it has one.
    description: Option<BTreeMap<String, String>>,
}

/// What the replay takes from a bag as its inputs, decided from its [`Survey`].
struct Plan {
    /// How its messages are taken.
    routes: Routes,
    /// The bus inputs fed.
    present: BTreeSet<&'static str>,
    /// Their log times, ns, ascending.
    inputs: Vec<u64>,
    /// The robot's topics read through its profile, each with the input it feeds.
    robot_topics: Vec<(String, &'static str)>,
    /// Topics neither replayed nor compared, with their types.
    ignored: BTreeMap<String, String>,
}

impl Survey {
    /// Surveys `bag`: from its index if it has one, else by reading it through (also when the
    /// index is damaged: the messages are what is replayed, and reading them checks every
    /// chunk). The clock's channel is checked here, the inputs' by [`Survey::plan`].
    fn of(bag: &Bag) -> Result<Self, BagError> {
        let mut survey = Self {
            clock: Vec::new(),
            channels: BTreeMap::new(),
            description: None,
        };
        let metadata = match bag.index().ok().flatten() {
            Some(index) => {
                for indexed in &index.channels {
                    survey.note(&indexed.channel, &indexed.log_times)?;
                }
                index.metadata
            }
            None => {
                let mut messages = bag.messages();
                for msg in messages.by_ref() {
                    let msg = msg?;
                    survey.note(&msg.channel, &[msg.log_time])?;
                }
                messages.metadata().to_vec()
            }
        };
        survey.description = metadata
            .into_iter()
            .find_map(|(name, metadata)| (name == RUN_METADATA).then_some(metadata));
        survey.clock.sort_unstable();
        Ok(survey)
    }

    /// Notes the messages of `channel` logged at `log_times` (ns).
    fn note(&mut self, channel: &Arc<ChannelInfo>, log_times: &[u64]) -> Result<(), BagError> {
        if log_times.is_empty() {
            return Ok(());
        }
        if channel.topic == rosi_bus::Clock::ROS_TOPIC {
            check_channel::<<rosi_bus::Clock as BagTopic>::Ros>(channel)?;
            self.clock.extend_from_slice(log_times);
            return Ok(());
        }
        self.channels
            .entry((channel.topic.clone(), channel.schema_name.clone()))
            .or_insert_with(|| (Arc::clone(channel), Vec::new()))
            .1
            .extend_from_slice(log_times);
        Ok(())
    }

    /// The inputs: the bus topics, or for a bag recorded from the robot's own topics (its
    /// flipper positions and no bus joint states) those topics read through the profile of
    /// `topics`, with the bus topics that are not the profile's. Each channel is taken as
    /// [`Routes::route`] takes its messages, and its type checked so.
    fn plan(&self, topics: RobotTopics) -> Result<Plan, BagError> {
        let channels = || self.channels.values().map(|(channel, _)| channel);
        let robot_bag = channels().any(|c| topics.topic(c) == Some(RobotTopic::Arms))
            && !channels().any(|c| c.topic == JointState::ROS_TOPIC);
        let routes = Routes {
            robot: robot_bag.then_some(topics),
        };
        let mut present = BTreeSet::new();
        let mut inputs = Vec::new();
        let mut robot_topics = BTreeMap::new();
        let mut ignored = BTreeMap::new();
        for (channel, times) in self.channels.values() {
            match routes.route(channel)? {
                Some(Route::Bus(topic)) => {
                    present.insert(topic);
                    inputs.extend_from_slice(times);
                }
                Some(Route::Robot(topic)) => {
                    present.insert(topic.bus_topic());
                    inputs.extend_from_slice(times);
                    robot_topics.insert(topic, (channel.topic.clone(), topic.bus_topic()));
                }
                None if !is_output(channel) => {
                    ignored
                        .entry(channel.topic.clone())
                        .or_insert_with(|| channel.schema_name.clone());
                }
                None => {}
            }
        }
        inputs.sort_unstable();
        Ok(Plan {
            routes,
            present,
            inputs,
            robot_topics: robot_topics.into_values().collect(),
            ignored,
        })
    }
}

/// The first gap longer than [`MAX_GAP_S`] between consecutive `times` (ns, ascending): its
/// start after the first time and its length, s.
fn first_long_gap(times: &[u64]) -> Option<(f64, f64)> {
    let first = *times.first()?;
    times.windows(2).find_map(|pair| {
        let gap_s = (pair[1] - pair[0]) as f64 * 1e-9;
        (gap_s > MAX_GAP_S).then(|| ((pair[0] - first) as f64 * 1e-9, gap_s))
    })
}

/// The tick times of the replay, ns, ascending: every `period_ns` (the controller's period)
/// from the first of the bag's `clock` (its `/clock` messages' log times, ascending), or of
/// its `inputs` (ascending) where it has no clock, until the first tick at or after their
/// last (so that every input is published). A clock of the controller's period, as `sim`
/// and `run` record, gives its own times; another (a simulator's at 1 kHz, or one missing a
/// message) is followed at the controller's period, as the controller ran on the robot.
/// [`ReplayError::ClockGap`] (naming the bag `path`) where those times stop for longer than
/// [`MAX_GAP_S`].
fn tick_times(
    clock: &[u64],
    inputs: &[u64],
    period_ns: u64,
    path: &Path,
) -> Result<Ticks, ReplayError> {
    let (what, times) = if clock.is_empty() {
        ("the inputs", inputs)
    } else {
        ("the /clock messages", clock)
    };
    if let Some((after_s, gap_s)) = first_long_gap(times) {
        return Err(ReplayError::ClockGap {
            path: path.to_path_buf(),
            what,
            after_s,
            gap_s,
        });
    }
    let (Some(&first_ns), Some(&last)) = (times.first(), times.last()) else {
        return Ok(Ticks {
            first_ns: 0,
            period_ns,
            count: 0,
        });
    };
    Ok(Ticks {
        first_ns,
        period_ns,
        count: (last - first_ns).div_ceil(period_ns) + 1,
    })
}

/// The replay's tick times: `count` ticks every `period_ns` from `first_ns` (ns), made as
/// they are reached (a long bag at a short period is many ticks, not memory).
#[derive(Debug, Clone, Copy)]
struct Ticks {
    first_ns: u64,
    period_ns: u64,
    count: u64,
}

impl Ticks {
    /// The tick times, ns, ascending (the last at most `u64::MAX`).
    fn times(self) -> impl Iterator<Item = u64> {
        (0..self.count).map(move |k| {
            self.first_ns
                .saturating_add(k.saturating_mul(self.period_ns))
        })
    }

    /// The time the ticks cover, s: one period each.
    fn duration_s(self) -> f64 {
        self.count as f64 * self.period_ns as f64 * 1e-9
    }
}

/// Replays the bag of `options`.
pub fn replay(options: &ReplayOptions) -> Result<ReplayReport, ReplayError> {
    let wall = Instant::now();
    let profile = match &options.profile {
        Some(path) => Profile::load(path)?,
        None => Profile::rosi()?,
    };
    let bag = Bag::open(&options.bag)?;
    let prefix = unique_prefix("replay");
    let bus = Bus::open(&prefix, "replay")?;
    let mut publishers = Inputs::new(&bus)?;
    let mut outputs = Outputs::new(&bus)?;
    let topics = RobotTopics::of(profile);
    let arms_topic = topics.name(RobotTopic::Arms).to_owned();
    let survey = Survey::of(&bag)?;
    let plan = survey.plan(topics)?;
    publishers.robot = plan.routes.robot.as_ref().map(RobotInputs::new);
    let description = survey.description.as_ref();
    let run = RecordedRun::from_metadata(description, options.run.as_ref()).map_err(|reason| {
        ReplayError::Description {
            path: options.bag.clone(),
            reason,
        }
    })?;
    let mission = run.mission().map_err(|reason| ReplayError::Description {
        path: options.bag.clone(),
        reason,
    })?;
    if plan.inputs.is_empty() {
        return Err(ReplayError::NoInput {
            path: options.bag.clone(),
            topics: format!(
                "{} (or, from the robot's own topics, the profile's {arms_topic})",
                INPUT_TOPICS.join(", ")
            ),
        });
    }
    let present = &plan.present;
    let missing = INPUT_TOPICS
        .into_iter()
        .filter(|t| !present.contains(t))
        .collect();
    // At least a nanosecond: a validated configuration's period is positive, but may round
    // to 0 ns.
    let step_ns = ((run.config.pfc.sample_time * 1e9).round() as u64).max(1);
    let ticks = tick_times(&survey.clock, &plan.inputs, step_ns, &options.bag)?;
    let offset = ticks.first_ns;

    let recording = options
        .record
        .as_deref()
        .map(|path| {
            let metadata = description.cloned().map_or_else(|| run.metadata(), Ok)?;
            Recording::start(&prefix, path, metadata, BUS_TIMEOUT)
        })
        .transpose()?;
    let core = ControllerCore::new(run.controller, &run.config, &RobotGeometry::rosi(), mission)?;
    let controller_prefix = prefix.clone();
    let handle = std::thread::spawn(move || -> Result<ControllerLog, BusError> {
        let bus = Bus::open(&controller_prefix, controller::CONTROLLER_NODE)?;
        controller::run_node(&bus, core, BUS_TIMEOUT)
    });
    let odometry = (options.odometry && present.contains(PointCloud::ROS_TOPIC))
        .then(|| odometry::spawn(&prefix, run.odometry_config(), BUS_TIMEOUT));
    let participants = crate::record::participants(recording.as_ref(), odometry.as_ref());
    let result = std::thread::scope(|scope| -> Result<(), ReplayError> {
        let mut reader = Reader::start(scope, &bag, &plan.routes, offset, options.compare);
        let mut owner = ClockOwner::lock_step(&bus, &participants, step_ns, BUS_TIMEOUT)?;
        owner.wait_for_participants()?;
        let start = Instant::now();
        for t in ticks.times() {
            reader.take_due(t, Some(&mut publishers), &mut outputs)?;
            if let Pacing::Rate(rate) = options.pacing {
                let due = Duration::from_secs_f64((t - offset) as f64 * 1e-9 / rate);
                if let Some(wait) = due.checked_sub(start.elapsed()) {
                    std::thread::sleep(wait);
                }
            }
            owner.tick()?;
            outputs.compare_queued(offset)?;
        }
        if options.compare {
            // The recorded outputs after the last tick's inputs; the inputs logged after the
            // last tick are not published, as without `--compare`.
            reader.take_due(u64::MAX, None, &mut outputs)?;
        }
        Ok(())
    });
    let controller = handle.join().map_err(|_| ReplayError::ControllerPanic)?;
    let odometry = odometry.map(OdometryThread::join).transpose();
    let recording = recording.map(Recording::finish).transpose();
    result?;
    let controller = controller.map_err(ReplayError::Controller)?;
    let odometry = odometry?.filter(|_| present.contains(GroundTruth::ROS_TOPIC));
    let recording = recording?;
    drop(bus);
    Ok(ReplayReport {
        bag: options.bag.clone(),
        ticks: ticks.count,
        duration_s: ticks.duration_s(),
        wall_s: wall.elapsed().as_secs_f64(),
        dropped: publishers
            .robot
            .map(|robot| robot.dropped.into_iter().collect())
            .unwrap_or_default(),
        published: publishers.published,
        robot_topics: plan.robot_topics,
        missing,
        ignored: plan.ignored.into_iter().collect(),
        comparisons: if options.compare {
            outputs.finish()
        } else {
            Vec::new()
        },
        controller,
        odometry,
        recording,
    })
}

/// Whether `channel` is an output topic (recomputed by the replay, so not replayed).
fn is_output(channel: &ChannelInfo) -> bool {
    [
        FlipperCommand::ROS_TOPIC,
        TractionCommand::ROS_TOPIC,
        ControllerStatus::ROS_TOPIC,
        Odometry::ROS_TOPIC,
    ]
    .contains(&channel.topic.as_str())
}
