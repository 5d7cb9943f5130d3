//! `--record FILE.mcap`: the recorder node of `rosi-bag` on its own thread, as a lock-step
//! participant of a run, and the run's description in the bag (so that `rosi-cli replay`
//! rebuilds the same controller).

use crate::sim::controller::{CONTROLLER_NODE, ControllerKind};
use crate::sim::mission::Mission;
use crate::sim::run::RunConfig;
use rosi_bag::recorder::{self, Mode, RECORDER_NODE, RecordError, RecordSummary};
use rosi_bag::{BagError, BagInfo, BagWriter};
use rosi_bus::Bus;
use rosi_pfc::Config;
use rosi_sim::ScenarioKind;
use std::collections::BTreeMap;
use std::path::Path;
use std::thread::JoinHandle;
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
        let mut writer = BagWriter::create(path)?;
        writer.write_metadata(RUN_METADATA, metadata)?;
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

/// The lock-step participants of a run: the controller and, if recording, the recorder.
pub fn participants(recording: Option<&Recording>) -> Vec<&'static str> {
    std::iter::once(CONTROLLER_NODE)
        .chain(recording.map(|_| RECORDER_NODE))
        .collect()
}

/// The description of `config` for the bag: [`RecordedRun::metadata`] and the seed.
pub fn run_metadata(config: &RunConfig) -> Result<BTreeMap<String, String>, RecordingError> {
    let run = RecordedRun {
        scenario: config.scenario,
        controller: config.controller,
        speed: config.speed(),
        config: config.controller_config(),
    };
    let mut metadata = run.metadata()?;
    metadata.insert("seed".to_owned(), config.seed.to_string());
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
}

impl RecordedRun {
    /// The run described in `info`, or, for a bag without a description (one of ROS 2
    /// tools), the default run of `fallback`.
    pub fn from_bag(info: &BagInfo, fallback: ScenarioKind) -> Result<Self, String> {
        let Some(meta) = info.metadata(RUN_METADATA) else {
            let config = RunConfig::new(fallback, ControllerKind::Pfc);
            return Ok(Self {
                scenario: fallback,
                controller: ControllerKind::Pfc,
                speed: config.speed(),
                config: config.controller_config(),
            });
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
        let speed = get("speed_m_s")?
            .parse()
            .map_err(|e| format!("speed_m_s: {e}"))?;
        let config =
            Config::from_toml_str(get("controller_config")?).map_err(|e| format!("{e}"))?;
        Ok(Self {
            scenario,
            controller,
            speed,
            config,
        })
    }

    /// The description for a bag: scenario, controller, speed (m/s) and the whole controller
    /// configuration (TOML), each value exact.
    pub fn metadata(&self) -> Result<BTreeMap<String, String>, RecordingError> {
        let controller =
            toml::to_string(&self.config).map_err(|e| RecordingError::Describe(e.to_string()))?;
        Ok(BTreeMap::from([
            ("scenario".to_owned(), self.scenario.name().to_owned()),
            ("controller".to_owned(), self.controller.name().to_owned()),
            ("speed_m_s".to_owned(), format!("{:?}", self.speed)),
            ("controller_config".to_owned(), controller),
        ]))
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
