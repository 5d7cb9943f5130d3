//! `rosi-cli run`: the driver bridge and the controller node over rosi-bus, free-running
//! against a ROS 2 robot (the real ROSI, or `rosi-cli sim --ros2`).
//!
//! [`run`] starts the [`Bridge`] of the robot profile (ROS 2 telemetry onto the bus, bus
//! commands through the watchdog and limits onto ROS 2), the 3D odometry node of rosi-odom on
//! its own thread (the bridged VLP-16 clouds and IMU in, `Odometry` out), and runs the
//! controller ([`controller::FreeRunning`]) in the calling thread every sample time of its
//! configuration until the stop flag is set (the binary sets it on SIGINT or SIGTERM). On the
//! way out the controller publishes zero speeds and the bridge sends zero speeds to the robot
//! before it leaves the DDS domain.
//!
//! With [`RunOptions::record`], the free-running recorder node of `rosi-bag` records every bus
//! topic into an MCAP bag described as a run of the preset's scenario
//! ([`RecordedRun::metadata`]), so that `rosi-cli replay` rebuilds the controller. It
//! subscribes before the bridge and the nodes start, and it is stopped by a flag of its own
//! only once the controller and the odometry ended, so the controller's final zero speeds are
//! in the bag, which it then finishes (summary and indexes) whatever stopped the run.

pub mod controller;

use crate::record::{self, FreeRecording, RecordedRun, RecordingError};
use crate::sim::controller::{ControllerKind, ControllerLog};
use crate::sim::mission::SpeedError;
use crate::sim::run::{RAIL_SPEED, STEP_SPEED};
use crate::sim::{ControllerCore, Mission};
use controller::{FreeRunStats, FreeRunning};
use rosi_bag::recorder::RecordSummary;
use rosi_bus::{Bus, BusError, unique_prefix};
use rosi_driver::{Bridge, BridgeError, BridgeStats, Profile};
use rosi_kinematics::RobotGeometry;
use rosi_odom::node::{OdometryLog, OdometryNode, OdometryNodeConfig};
use rosi_odom::odom3d::Odometry3dConfig;
use rosi_pfc::{Config, ConfigError, SequenceConfig};
use rosi_sim::ScenarioKind;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// The obstacle the sequence is tuned for: its table of thresholds and references, or the
/// choice of the table from the laser profile of the obstacle ahead.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preset {
    /// The thesis' 0.14 m step (Table 5.2), default speed [`STEP_SPEED`].
    Step,
    /// The thesis' AS68 rail (Table 5.4), default speed [`RAIL_SPEED`].
    Rail,
    /// A step of 0.22-0.28 m, higher than the thesis' table was made for
    /// ([`SequenceConfig::high_step`]), default speed [`STEP_SPEED`].
    HighStep,
    /// The step, the rail or the drop table (the high-step one with `[choice] max_step_m`
    /// below `max_high_step_m`), chosen from the 2D laser's profile
    /// of each obstacle as the robot approaches it, the rail table until then
    /// ([`Config::choosing`]); default speed [`STEP_SPEED`], the slower, since the obstacle is
    /// not known when the run starts.
    Auto,
}

impl Preset {
    /// The controller configuration of the preset (the default parameters with its table or
    /// its choice).
    pub fn config(self) -> Config {
        match self {
            Preset::Step => Config::with_sequence(SequenceConfig::thesis_step()),
            Preset::Rail => Config::with_sequence(SequenceConfig::thesis_rail()),
            Preset::HighStep => Config::with_sequence(SequenceConfig::high_step()),
            Preset::Auto => Config::choosing(),
        }
    }

    /// The thesis' forward speed for the obstacle, m/s.
    pub fn speed(self) -> f64 {
        match self {
            Preset::Step | Preset::HighStep | Preset::Auto => STEP_SPEED,
            Preset::Rail => RAIL_SPEED,
        }
    }

    /// The simulated scenario of the obstacle (the run description of a recording): for
    /// `Auto` the rail's, whose table is in force until a choice.
    pub fn scenario(self) -> ScenarioKind {
        match self {
            Preset::Step | Preset::HighStep => ScenarioKind::Step,
            Preset::Rail | Preset::Auto => ScenarioKind::Rail,
        }
    }
}

/// What `rosi-cli run` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOptions {
    /// The flipper control law.
    pub controller: ControllerKind,
    /// The obstacle preset (used when `config` is `None`, and for the default speed).
    pub preset: Preset,
    /// Forward speed, m/s; `None`: the preset's.
    pub speed: Option<f64>,
    /// Controller parameters; `None`: defaults with the preset's sequence table.
    pub config: Option<Config>,
    /// Record every bus topic into this MCAP bag.
    pub record: Option<PathBuf>,
    /// The odometry's parameters.
    pub odometry: Odometry3dConfig,
}

/// Why `rosi-cli run` could not run or stopped on an error.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// The controller refused its configuration.
    #[error("controller configuration: {0}")]
    Config(#[from] ConfigError),
    /// The forward speed is not one ROSI can drive.
    #[error(transparent)]
    Speed(#[from] SpeedError),
    /// The sample time is not a positive duration.
    #[error("the sample time {0} s is not a positive duration")]
    SampleTime(f64),
    /// The driver bridge failed.
    #[error("driver: {0}")]
    Bridge(#[from] BridgeError),
    /// The controller node's bus failed.
    #[error("controller node: {0}")]
    Controller(#[from] BusError),
    /// The odometry node's bus failed.
    #[error("odometry node: {0}")]
    Odometry(BusError),
    /// The odometry thread panicked.
    #[error("the odometry node panicked")]
    OdometryPanic,
    /// The recording failed.
    #[error(transparent)]
    Recording(#[from] RecordingError),
}

/// How often the odometry node looks at the stop flag when no data arrives.
const ODOMETRY_POLL: Duration = Duration::from_millis(50);

/// A finished `rosi-cli run`.
#[derive(Debug)]
pub struct RunSummary {
    /// The driver's counters.
    pub driver: Arc<BridgeStats>,
    /// The controller's counters.
    pub controller: FreeRunStats,
    /// The controller's log (sequence transitions, step errors, fallbacks).
    pub log: ControllerLog,
    /// The odometry's log (revolutions, estimates, failures with reasons).
    pub odometry: OdometryLog,
    /// What the recorder wrote, with [`RunOptions::record`].
    pub recording: Option<RecordSummary>,
}

/// Runs the bridge of `profile` and the controller of `options` until `stop` is set.
pub fn run(
    profile: &Profile,
    options: &RunOptions,
    stop: &AtomicBool,
) -> Result<RunSummary, LiveError> {
    let run = RecordedRun::live(
        options.controller,
        options.preset,
        options.speed,
        options.config.clone(),
        options.odometry.clone(),
    )?;
    let (config, speed) = (&run.config, run.speed);
    let geometry = RobotGeometry::rosi();
    let period = Duration::try_from_secs_f64(config.pfc.sample_time)
        .ok()
        .filter(|p| !p.is_zero())
        .ok_or(LiveError::SampleTime(config.pfc.sample_time))?;
    let core = ControllerCore::new(
        options.controller,
        config,
        &geometry,
        Mission::Straight { speed },
    )?;
    let controller = FreeRunning::new(core, profile.watchdog_timeout);
    let writer = options
        .record
        .as_deref()
        .map(|path| record::create_bag(path, run.metadata()?))
        .transpose()?;
    log::info!(
        "rosi-cli run: {} controller at {:.0} Hz, {speed} m/s, on DDS domain {}",
        options.controller.name(),
        1.0 / period.as_secs_f64(),
        profile.ros.domain_id
    );
    let prefix = unique_prefix("run");
    let recorder_stop = AtomicBool::new(false);
    std::thread::scope(|scope| {
        let recording = writer
            .map(|writer| FreeRecording::start(scope, &prefix, writer, &recorder_stop))
            .transpose()?;
        let odometry = RecordedRun::odometry_node(options.odometry.clone());
        let nodes = run_nodes(profile, &prefix, controller, odometry, period, stop);
        // The controller and the odometry ended, their last messages sent: the recorder
        // writes what is queued and finishes the bag.
        recorder_stop.store(true, Ordering::SeqCst);
        let recording = recording.map(FreeRecording::finish).transpose();
        let summary = nodes?;
        Ok(RunSummary {
            recording: recording?,
            ..summary
        })
    })
}

/// The bridge, the odometry and the controller of [`run`] until `stop` is set (the summary
/// without a recording).
fn run_nodes(
    profile: &Profile,
    prefix: &str,
    controller: FreeRunning,
    odometry: OdometryNodeConfig,
    period: Duration,
    stop: &AtomicBool,
) -> Result<RunSummary, LiveError> {
    let bridge = Bridge::start(profile, prefix)?;
    let driver = Arc::clone(bridge.stats());
    let (result, odometry) = std::thread::scope(|scope| {
        let odometry = scope.spawn(|| {
            let bus = Bus::open(prefix, "odometry")?;
            OdometryNode::new(&bus, odometry)?.run_free(stop, ODOMETRY_POLL)
        });
        let result = Bus::open(prefix, "controller")
            .and_then(|bus| controller::run_node(&bus, controller, period, stop));
        // The controller ended (stop, or an error): the odometry follows it.
        stop.store(true, Ordering::SeqCst);
        (result, odometry.join())
    });
    // The bridge sends zero speeds to the robot whatever happened to the controller.
    let bridge_result = bridge.shutdown();
    let (log, stats) = result?;
    bridge_result?;
    let odometry = odometry
        .map_err(|_| LiveError::OdometryPanic)?
        .map_err(LiveError::Odometry)?;
    Ok(RunSummary {
        driver,
        controller: stats,
        log,
        odometry,
        recording: None,
    })
}
