//! `--record FILE.mcap`: the recorder node of `rosi-bag` on its own thread, as a lock-step
//! participant of a simulated run ([`Recording`]) or free-running beside `rosi-cli run`
//! ([`FreeRecording`]), and the run's description in the bag (so that `rosi-cli replay`
//! rebuilds the same controller and knows whether the odometry ran).

use crate::live::Preset;
use crate::sim::controller::{CONTROLLER_NODE, ControllerKind};
use crate::sim::mission::{Mission, SpeedError, forward_speed};
use crate::sim::odometry::{ODOMETRY_NODE, OdometryThread};
use crate::sim::run::RunConfig;
use rosi_bag::recorder::{self, Mode, RECORDER_NODE, RecordError, RecordSummary, Recorder};
use rosi_bag::{BagError, BagWriter};
use rosi_bus::Bus;
use rosi_kinematics::RobotGeometry;
use rosi_odom::config::Parameters;
use rosi_odom::node::OdometryNodeConfig;
use rosi_odom::odom3d::Odometry3dConfig;
use rosi_pfc::Config;
use rosi_sim::ScenarioKind;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::thread::{JoinHandle, Scope, ScopedJoinHandle};
use std::time::Duration;

/// The name of the bag's metadata record that describes the run.
pub const RUN_METADATA: &str = "rosi_run";

/// Why a recording failed.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// The bag could not be created.
    #[error(transparent)]
    Bag(Box<BagError>),
    /// The recorder node failed.
    #[error(transparent)]
    Recorder(Box<RecordError>),
    /// The recorder thread panicked.
    #[error("the recorder node panicked")]
    Panic,
    /// The run description could not be written.
    #[error("run description: {0}")]
    Describe(String),
}

impl From<BagError> for RecordingError {
    fn from(e: BagError) -> Self {
        Self::Bag(Box::new(e))
    }
}

impl From<RecordError> for RecordingError {
    fn from(e: RecordError) -> Self {
        Self::Recorder(Box::new(e))
    }
}

/// A recorder node running on its own thread.
#[derive(Debug)]
pub struct Recording {
    handle: JoinHandle<Result<RecordSummary, RecordError>>,
}

impl Recording {
    /// Creates the bag `path` with the run description `metadata` and starts the recorder
    /// as the lock-step participant [`RECORDER_NODE`] on the bus `prefix`. Ctrl-C from now on
    /// finishes the bag, then ends the process with status 130.
    pub fn start(
        prefix: &str,
        path: &Path,
        metadata: BTreeMap<String, String>,
        timeout: Duration,
    ) -> Result<Self, RecordingError> {
        let writer = create_bag(path, metadata)?;
        recorder::install_interrupt_handler();
        let prefix = prefix.to_owned();
        let handle = std::thread::spawn(move || {
            let bus = Bus::open(&prefix, RECORDER_NODE)?;
            let summary = recorder::run_recorder(&bus, writer, Mode::LockStep { timeout })?;
            if summary.interrupted {
                eprintln!("rosi-cli: interrupted; {summary}");
                std::process::exit(130);
            }
            Ok(summary)
        });
        Ok(Self { handle })
    }

    /// [`start`](Self::start) for the run `config` on the bus `prefix`, if `config.record`
    /// asks for a bag.
    pub fn start_for(
        prefix: &str,
        config: &RunConfig,
        timeout: Duration,
    ) -> Result<Option<Self>, RecordingError> {
        config
            .record
            .as_deref()
            .map(|path| Self::start(prefix, path, run_metadata(config)?, timeout))
            .transpose()
    }

    /// Waits for the recorder to finish the bag (after the clock owner went away).
    pub fn finish(self) -> Result<RecordSummary, RecordingError> {
        Ok(self.handle.join().map_err(|_| RecordingError::Panic)??)
    }
}

/// The free-running recorder node of `rosi-cli run`, on a thread of a
/// [`std::thread::scope`]. It never touches SIGINT: the caller decides when the recording
/// ends (after the controller's final zero speeds) by setting its stop flag.
#[derive(Debug)]
pub struct FreeRecording<'scope> {
    handle: ScopedJoinHandle<'scope, Result<RecordSummary, RecordError>>,
}

impl<'scope> FreeRecording<'scope> {
    /// Starts the recorder of `writer` on a thread of `scope`, on the bus `prefix`, until
    /// `stop` is set; returns once it has subscribed to every topic, so that nothing the
    /// nodes started afterwards publish is missed.
    pub fn start<'env>(
        scope: &'scope Scope<'scope, 'env>,
        prefix: &str,
        writer: BagWriter,
        stop: &'env AtomicBool,
    ) -> Result<Self, RecordingError> {
        let (subscribed, ready) = std::sync::mpsc::channel();
        let prefix = prefix.to_owned();
        let handle = scope.spawn(move || {
            let bus = Bus::open(&prefix, RECORDER_NODE)?;
            let recorder = Recorder::new(&bus, writer, Mode::FreeRunning { stop })?;
            // The caller only stops listening once it has its answer.
            let _ = subscribed.send(());
            recorder.run()
        });
        let recording = Self { handle };
        match ready.recv() {
            Ok(()) => Ok(recording),
            // The thread ended before it subscribed: its error.
            Err(_) => Err(recording.finish().err().unwrap_or(RecordingError::Panic)),
        }
    }

    /// Waits for the recorder to finish the bag (after its stop flag was set).
    pub fn finish(self) -> Result<RecordSummary, RecordingError> {
        Ok(self.handle.join().map_err(|_| RecordingError::Panic)??)
    }
}

/// Creates the bag `path` with the run description `metadata` ([`RUN_METADATA`]).
pub fn create_bag(
    path: &Path,
    metadata: BTreeMap<String, String>,
) -> Result<BagWriter, RecordingError> {
    let mut writer = BagWriter::create(path)?;
    writer.write_metadata(RUN_METADATA, metadata)?;
    Ok(writer)
}

/// The lock-step participants of a run: the controller and, if recording, the recorder and,
/// if it runs, the odometry.
pub fn participants(
    recording: Option<&Recording>,
    odometry: Option<&OdometryThread>,
) -> Vec<&'static str> {
    std::iter::once(CONTROLLER_NODE)
        .chain(recording.map(|_| RECORDER_NODE))
        .chain(odometry.map(|_| ODOMETRY_NODE))
        .collect()
}

/// The description of `config` for the bag: [`RecordedRun::metadata`], the seed and, with
/// the odometry, the azimuth step of the simulated VLP-16 (which shapes the recorded clouds,
/// not the node). The odometry node must be one a bag describes
/// ([`RecordedRun::odometry_node`]: ROSI's mounts and priors, any parameters), else a replay
/// could not rebuild it.
pub fn run_metadata(config: &RunConfig) -> Result<BTreeMap<String, String>, RecordingError> {
    if let Some(setup) = &config.odometry
        && setup.node != RecordedRun::odometry_node(setup.node.odometry.clone())
    {
        return Err(RecordingError::Describe(
            "the odometry node's mounts or priors are not the robot's \
             (OdometryNodeConfig::for_geometry), the only ones a bag describes"
                .to_owned(),
        ));
    }
    let run = RecordedRun {
        scenario: config.scenario,
        controller: config.controller,
        speed: config.speed(),
        config: config.controller_config(),
        odometry: config.odometry.is_some(),
        odometry_parameters: config
            .odometry
            .as_ref()
            .map(|setup| setup.node.odometry.clone())
            .unwrap_or_default(),
    };
    let mut metadata = run.metadata()?;
    metadata.insert("seed".to_owned(), config.seed.to_string());
    if let Some(setup) = &config.odometry {
        metadata.insert(
            "lidar_azimuth_resolution_deg".to_owned(),
            format!("{:?}", setup.azimuth_resolution_deg),
        );
    }
    Ok(metadata)
}

/// The controller of a recorded run, rebuilt from its description.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedRun {
    /// The scenario.
    pub scenario: ScenarioKind,
    /// The control law.
    pub controller: ControllerKind,
    /// Forward speed, m/s.
    pub speed: f64,
    /// The controller configuration.
    pub config: Config,
    /// Whether the odometry node ran (with [`RecordedRun::odometry_config`]).
    pub odometry: bool,
    /// The odometry's parameters (the defaults for a bag that does not say).
    pub odometry_parameters: Odometry3dConfig,
}

impl RecordedRun {
    /// The run of `rosi-cli run`: the control law `controller` with the configuration
    /// `config`, or the defaults with the sequence table of `preset`, at `speed` (m/s; default
    /// the preset's), the odometry with `odometry_parameters`. A replay of a bag without a run
    /// description (one of ROS 2 tools, or recorded from the robot's own topics) can be given
    /// it.
    pub fn live(
        controller: ControllerKind,
        preset: Preset,
        speed: Option<f64>,
        config: Option<Config>,
        odometry_parameters: Odometry3dConfig,
    ) -> Result<Self, SpeedError> {
        Ok(Self {
            scenario: preset.scenario(),
            controller,
            speed: forward_speed(speed.unwrap_or(preset.speed()), &RobotGeometry::rosi())?,
            config: config.unwrap_or_else(|| preset.config()),
            odometry: true,
            odometry_parameters,
        })
    }

    /// The run of a bag's description (its [`RUN_METADATA`] record); for a bag without one (of
    /// ROS 2 tools, or recorded from the robot's own topics) `given`, or the default run of
    /// `sim --scenario rail`. A bag with a description refuses a `given` run: it says how it
    /// was run.
    pub fn from_metadata(
        description: Option<&BTreeMap<String, String>>,
        given: Option<&RecordedRun>,
    ) -> Result<Self, String> {
        let meta = match (description, given) {
            (Some(_), Some(_)) => {
                return Err(
                    "the bag describes its run (controller, speed, sequence table), so \
                            it is replayed as it was run: a controller, preset, speed or \
                            configuration is for a bag without a description"
                        .to_owned(),
                );
            }
            (None, Some(run)) => return Ok(run.clone()),
            (None, None) => {
                let config = RunConfig::new(ScenarioKind::Rail, ControllerKind::Pfc);
                return Ok(Self {
                    scenario: ScenarioKind::Rail,
                    controller: ControllerKind::Pfc,
                    speed: config.speed(),
                    config: config.controller_config(),
                    odometry: false,
                    odometry_parameters: Odometry3dConfig::default(),
                });
            }
            (Some(meta), None) => meta,
        };
        let get = |key: &str| {
            meta.get(key)
                .ok_or_else(|| format!("run description without {key:?}"))
        };
        let scenario: ScenarioKind = get("scenario")?.parse().map_err(|e| format!("{e}"))?;
        let controller = match get("controller")?.as_str() {
            "pfc" => ControllerKind::Pfc,
            "qp" => ControllerKind::Qp,
            other => return Err(format!("unknown controller {other:?}")),
        };
        let speed: f64 = get("speed_m_s")?
            .parse()
            .map_err(|e| format!("speed_m_s: {e}"))?;
        let speed =
            forward_speed(speed, &RobotGeometry::rosi()).map_err(|e| format!("speed_m_s: {e}"))?;
        let config =
            Config::from_toml_str(get("controller_config")?).map_err(|e| format!("{e}"))?;
        // Bags recorded before the odometry was described had none.
        let odometry = meta
            .get("odometry")
            .map_or(Ok(false), |v| v.parse())
            .map_err(|e| format!("odometry: {e}"))?;
        // Bags recorded before the odometry's parameters were described ran the defaults.
        let odometry_parameters = meta
            .get("odometry_config")
            .map_or(Ok(Odometry3dConfig::default()), |text| {
                Odometry3dConfig::from_toml_str(text)
            })
            .map_err(|e| format!("odometry_config: {e}"))?;
        Ok(Self {
            scenario,
            controller,
            speed,
            config,
            odometry,
            odometry_parameters,
        })
    }

    /// The description for a bag: scenario, controller, speed (m/s), the whole controller
    /// configuration (TOML), each value exact, whether the odometry ran and its parameters
    /// (TOML, exact).
    pub fn metadata(&self) -> Result<BTreeMap<String, String>, RecordingError> {
        let describe = |e: &dyn std::fmt::Display| RecordingError::Describe(e.to_string());
        let controller = toml::to_string(&self.config).map_err(|e| describe(&e))?;
        let odometry = self
            .odometry_parameters
            .to_toml()
            .map_err(|e| describe(&e))?;
        Ok(BTreeMap::from([
            ("scenario".to_owned(), self.scenario.name().to_owned()),
            ("controller".to_owned(), self.controller.name().to_owned()),
            ("speed_m_s".to_owned(), format!("{:?}", self.speed)),
            ("controller_config".to_owned(), controller),
            ("odometry".to_owned(), self.odometry.to_string()),
            ("odometry_config".to_owned(), odometry),
        ]))
    }

    /// The odometry node of every recorded run (`sim --odom`, `run`) with the parameters
    /// `odometry`: the sensor mounts of ROSI's URDF, the IMU and wheel priors.
    pub fn odometry_node(odometry: Odometry3dConfig) -> OdometryNodeConfig {
        OdometryNodeConfig {
            odometry,
            ..OdometryNodeConfig::for_geometry(&RobotGeometry::rosi())
        }
    }

    /// The odometry node of this run; the same node runs in a replay.
    pub fn odometry_config(&self) -> OdometryNodeConfig {
        Self::odometry_node(self.odometry_parameters.clone())
    }

    /// The drive of the run; the inspection route needs the simulated hall, which a bag does
    /// not hold.
    pub fn mission(&self) -> Result<Mission, String> {
        match self.scenario {
            ScenarioKind::Inspection => Err(
                "replaying the inspection scenario needs its route, which the bag does not hold"
                    .to_owned(),
            ),
            _ => Ok(Mission::Straight { speed: self.speed }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_description_round_trips_and_a_bad_speed_in_it_is_refused() {
        let run = RecordedRun::from_metadata(None, None).unwrap();
        let mut meta = run.metadata().unwrap();
        assert_eq!(
            RecordedRun::from_metadata(Some(&meta), None),
            Ok(run.clone())
        );
        // A run given for a bag that describes its own is refused.
        let given = RecordedRun::live(
            ControllerKind::Qp,
            Preset::Step,
            None,
            None,
            Odometry3dConfig::default(),
        )
        .unwrap();
        assert_eq!(
            RecordedRun::from_metadata(None, Some(&given)),
            Ok(given.clone())
        );
        let e = RecordedRun::from_metadata(Some(&meta), Some(&given)).unwrap_err();
        assert!(e.contains("the bag describes its run"), "{e}");
        for bad in ["NaN", "-0.1", "0.0", "7.5"] {
            meta.insert("speed_m_s".to_owned(), bad.to_owned());
            let e = RecordedRun::from_metadata(Some(&meta), None).unwrap_err();
            assert!(
                e.starts_with("speed_m_s: invalid forward speed"),
                "{bad}: {e}"
            );
        }
    }
}
