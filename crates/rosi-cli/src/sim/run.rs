//! One simulated run: the scenario, the two nodes on a bus of their own, the report.

use crate::sim::controller::{self, ControllerCore, ControllerKind, ControllerLog};
use crate::sim::mission::{Mission, Route, SpeedError, forward_speed};
use crate::sim::nodes::{self, NodeError, Sample};
use crate::sim::odometry;
use crate::sim::report::{
    BEYOND_OBSTACLE_M, Evaluator, FLAT_DISTANCE_M, Goal, INSPECTION_TIME_LIMIT_S, Report, Setup,
    TIME_LIMIT_S,
};
use rosi_bus::{Bus, BusError, unique_prefix};
use rosi_kinematics::{Pose, RobotGeometry, rotation_from_rpy};
use rosi_pfc::{Config, ConfigError, SequenceConfig};
use rosi_sim::{
    FlipperDrive, RAIL_BASE_WIDTH, STEP_LENGTH, Scenario, ScenarioKind, SensorConfig, Sim,
    SimConfig, SimError,
};
use std::time::Duration;

/// How long a node waits for its peer before the run fails.
const BUS_TIMEOUT: Duration = Duration::from_secs(10);
/// The thesis' speed on the step, m/s.
pub const STEP_SPEED: f64 = 0.11;
/// The thesis' speed on the rail, m/s.
pub const RAIL_SPEED: f64 = 0.13;
/// Wheeled-mode cruise speed of the inspection route away from the rail, m/s.
pub const CRUISE_SPEED: f64 = 0.4;
/// Half-width of the slow zone around the inspection rail, m.
const SLOW_ZONE_M: f64 = 1.5;

/// Everything a run is made of.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// The scenario.
    pub scenario: ScenarioKind,
    /// Noise seed of the simulator.
    pub seed: u64,
    /// Forward speed, m/s (the negotiation speed in the inspection task); `None`: the thesis'
    /// speed of the scenario.
    pub speed: Option<f64>,
    /// The flipper control law.
    pub controller: ControllerKind,
    /// Controller parameters; `None`: defaults with the thesis' sequence table of the scenario.
    pub config: Option<Config>,
    /// Obstacle height, m; `None`: the scenario's default.
    pub height: Option<f64>,
    /// Ground friction; `None`: the scenario's default.
    pub friction: Option<f64>,
    /// Standard deviation of the IMU orientation noise, rad; `None`: the sensor's default.
    pub imu_noise: Option<f64>,
    /// IMU mounting error (roll, pitch), rad: a constant attitude bias.
    pub imu_bias: [f64; 2],
    /// Record every bus topic of the run into this MCAP bag (`rosi-bag`).
    pub record: Option<std::path::PathBuf>,
    /// Run the 3D odometry node on the simulated VLP-16 (which it turns on).
    pub odometry: Option<crate::sim::odometry::OdometrySetup>,
    /// How the simulated flippers follow their commands.
    pub flipper_drive: FlipperDrive,
}

impl RunConfig {
    /// The defaults for `scenario` with `controller`.
    pub fn new(scenario: ScenarioKind, controller: ControllerKind) -> Self {
        Self {
            scenario,
            seed: 0,
            speed: None,
            controller,
            config: None,
            height: None,
            friction: None,
            imu_noise: None,
            imu_bias: [0.0; 2],
            record: None,
            odometry: None,
            flipper_drive: FlipperDrive::default(),
        }
    }

    /// The forward speed of the run, m/s.
    pub fn speed(&self) -> f64 {
        self.speed.unwrap_or(match self.scenario {
            ScenarioKind::Step | ScenarioKind::Drop => STEP_SPEED,
            _ => RAIL_SPEED,
        })
    }

    /// The simulated time limit of the run, s.
    pub fn time_limit_s(&self) -> f64 {
        match self.scenario {
            ScenarioKind::Inspection => INSPECTION_TIME_LIMIT_S,
            _ => TIME_LIMIT_S,
        }
    }

    /// The controller configuration of the run.
    pub fn controller_config(&self) -> Config {
        self.config.clone().unwrap_or_else(|| match self.scenario {
            ScenarioKind::Step | ScenarioKind::Flat => {
                Config::with_sequence(SequenceConfig::thesis_step())
            }
            ScenarioKind::Rail | ScenarioKind::Inspection => {
                Config::with_sequence(SequenceConfig::thesis_rail())
            }
            // Only the laser sees a drop coming: the pitch tells of it once the front is over.
            ScenarioKind::Drop => Config::choosing(),
        })
    }
}

/// Why a run could not be carried out (a failed run is not an error: see [`Report`]).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The simulator refused its configuration.
    #[error("simulator: {0}")]
    Sim(#[from] SimError),
    /// The controller refused its configuration.
    #[error("controller configuration: {0}")]
    Config(#[from] ConfigError),
    /// The route could not be built.
    #[error("route: {0}")]
    Route(#[from] rosi_kinematics::ControlError),
    /// The forward speed is not one ROSI can drive.
    #[error(transparent)]
    Speed(#[from] SpeedError),
    /// The control period is not a whole number of physics steps.
    #[error("the control period {period} s is not a whole number of physics steps of {dt} s")]
    Period {
        /// Control period, s.
        period: f64,
        /// Physics step, s.
        dt: f64,
    },
    /// The sim node failed.
    #[error("sim node: {0}")]
    SimNode(#[from] NodeError),
    /// The controller node failed, with the sim node's error if it failed too: two nodes that
    /// time out waiting for each other both fail, and either may have stopped first.
    #[error("controller node: {source}{}", also_failed(sim.as_deref()))]
    Controller {
        /// The controller's error.
        source: BusError,
        /// The sim node's error, if it failed too.
        sim: Option<Box<NodeError>>,
    },
    /// The controller thread panicked.
    #[error("the controller node panicked")]
    ControllerPanic,
    /// The recording of the run failed.
    #[error(transparent)]
    Recording(#[from] crate::record::RecordingError),
    /// The odometry node failed.
    #[error(transparent)]
    Odometry(#[from] crate::sim::odometry::OdometryError),
    /// The run behind ROS 2 failed.
    #[error(transparent)]
    Ros2(#[from] crate::sim::ros2::Ros2Error),
    /// A sweep's seeds would run past the largest seed, `u64::MAX`.
    #[error(
        "a sweep of {runs} runs from seed {seed} would run past the largest seed, {}",
        u64::MAX
    )]
    SweepSeeds {
        /// The first seed.
        seed: u64,
        /// The runs asked for.
        runs: usize,
    },
}

impl RunError {
    /// Whether the run stopped on the bus, a node timing out on another or seeing it leave,
    /// rather than on its configuration or the simulation. A case is deterministic, so a rerun
    /// gives its result unless the stall comes back (a sweep reruns such a case once).
    pub fn is_bus_stall(&self) -> bool {
        let stall = |e: &BusError| matches!(e, BusError::Timeout { .. } | BusError::Gone { .. });
        match self {
            RunError::Controller { source, .. } => stall(source),
            RunError::SimNode(NodeError::Bus(e)) => stall(e),
            RunError::Odometry(odometry::OdometryError::Bus(e)) => stall(e),
            _ => false,
        }
    }
}

/// The sim node's error beside the controller's, if there is one.
fn also_failed(sim: Option<&NodeError>) -> String {
    sim.map(|e| format!("; the sim node too: {e}"))
        .unwrap_or_default()
}

/// A finished run: the report and the recorded control periods.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The report.
    pub report: Report,
    /// One sample per control period.
    pub samples: Vec<Sample>,
    /// The scenario as simulated.
    pub scenario: Scenario,
}

/// A run set up and not started: the simulator in its scenario, the goal, the controller's
/// mission and configuration, and the setup of the report (shared by the lock-step run and
/// the run behind ROS 2, [`crate::sim::ros2`]).
pub(crate) struct Prepared {
    pub(crate) geometry: RobotGeometry,
    pub(crate) sim: Sim,
    pub(crate) scenario: Scenario,
    pub(crate) goal: Goal,
    pub(crate) mission: Mission,
    pub(crate) controller_config: Config,
    /// Physics steps per control period.
    pub(crate) steps: u32,
    pub(crate) setup: Setup,
}

/// Sets up the run `config`, with the 2D laser if `laser` (or if the controller chooses its
/// table from it).
pub(crate) fn prepare(config: &RunConfig, laser: bool) -> Result<Prepared, RunError> {
    let geometry = RobotGeometry::rosi();
    let mut scenario = Scenario::new(config.scenario);
    if let Some(h) = config.height {
        scenario = scenario.with_height(h);
    }
    if let Some(f) = config.friction {
        scenario = scenario.with_friction(f);
    }
    let controller_config = config.controller_config();
    let all = SensorConfig::for_geometry(&geometry);
    // In lock-step, the 2D laser only where the controller chooses its table from its profile.
    let laser = all
        .laser
        .filter(|_| laser || controller_config.choice.is_some());
    let mut sensors = all
        .without_ray_sensors()
        .with_lidar(config.odometry.as_ref().map(|o| o.lidar()))
        .with_laser(laser);
    if let Some(noise) = config.imu_noise {
        sensors.imu.orientation_noise = noise;
    }
    let [roll, pitch] = config.imu_bias;
    let mount = sensors.imu.mount;
    sensors.imu.mount = Pose::new(
        mount.translation,
        mount.rotation * rotation_from_rpy(roll, pitch, 0.0),
    );
    let sim_config = SimConfig::new(scenario)
        .with_seed(config.seed)
        .with_sensors(sensors.clone())
        .with_flipper_drive(config.flipper_drive);
    let start = sim_config.start;
    let sim = Sim::with_geometry(sim_config, geometry.clone())?;
    let speed = forward_speed(config.speed(), &geometry)?;
    let (goal, mission) = match scenario.kind {
        ScenarioKind::Flat => (
            Goal::Cross {
                finish_x: start.x + FLAT_DISTANCE_M,
                rest_x: (f64::NEG_INFINITY, f64::INFINITY),
            },
            Mission::Straight { speed },
        ),
        ScenarioKind::Step | ScenarioKind::Drop | ScenarioKind::Rail => {
            // The obstacle's far side; on a step the wheels rest on its top, past a rail or a
            // drop anywhere beyond.
            let d = scenario.obstacle_distance;
            let (edge, rest_to) = match scenario.kind {
                ScenarioKind::Rail => (d + RAIL_BASE_WIDTH / 2.0, f64::INFINITY),
                ScenarioKind::Step => (d, d + STEP_LENGTH),
                _ => (d, f64::INFINITY),
            };
            (
                Goal::Cross {
                    finish_x: edge + BEYOND_OBSTACLE_M,
                    rest_x: (edge, rest_to),
                },
                Mission::Straight { speed },
            )
        }
        ScenarioKind::Inspection => {
            let point = sim.inspection_point().map_or((0.0, 0.0), |p| (p.x, p.y));
            (
                Goal::Inspect {
                    point,
                    home: (start.x, start.y),
                },
                Mission::Route(Route::out_and_back(
                    start,
                    point,
                    scenario.obstacle_distance,
                    SLOW_ZONE_M,
                    CRUISE_SPEED.max(speed),
                    speed,
                )?),
            )
        }
    };
    let period = controller_config.pfc.sample_time;
    let steps = (period / sim.dt()).round();
    if steps < 1.0 || (steps * sim.dt() - period).abs() > 1e-9 {
        return Err(RunError::Period {
            period,
            dt: sim.dt(),
        });
    }
    let imu = sensors.imu;
    let setup = Setup {
        scenario: scenario.kind.name().to_owned(),
        controller: config.controller.name().to_owned(),
        seed: config.seed,
        speed_m_s: speed,
        obstacle_height_m: if scenario.kind == ScenarioKind::Flat {
            0.0
        } else {
            scenario.obstacle_height
        },
        obstacle_x_m: scenario.obstacle_distance,
        friction: scenario.friction,
        imu_noise_deg: imu.orientation_noise.to_degrees(),
        imu_bias_deg: [roll.to_degrees(), pitch.to_degrees()],
        flipper_drive: config.flipper_drive.name().to_owned(),
    };
    Ok(Prepared {
        geometry,
        sim,
        scenario,
        goal,
        mission,
        controller_config,
        steps: steps as u32,
        setup,
    })
}

/// Carries out the run `config`; `progress` gets the simulated time after each control period
/// and the time limit.
pub fn run(config: &RunConfig, progress: &mut dyn FnMut(f64)) -> Result<RunOutcome, RunError> {
    run_recording(config, progress).map(|(outcome, _)| outcome)
}

/// [`run`], with what the recorder wrote if `config.record` is set.
pub fn run_recording(
    config: &RunConfig,
    progress: &mut dyn FnMut(f64),
) -> Result<(RunOutcome, Option<rosi_bag::recorder::RecordSummary>), RunError> {
    let Prepared {
        geometry,
        mut sim,
        scenario,
        goal,
        mission,
        controller_config,
        steps,
        setup,
    } = prepare(config, false)?;
    let core = ControllerCore::new(config.controller, &controller_config, &geometry, mission)?;
    let prefix = unique_prefix("sim");
    let recording = crate::record::Recording::start_for(&prefix, config, BUS_TIMEOUT)?;
    let odometry = config
        .odometry
        .as_ref()
        .map(|o| odometry::spawn(&prefix, o.node.clone(), BUS_TIMEOUT));
    let participants = crate::record::participants(recording.as_ref(), odometry.as_ref());
    let controller_prefix = prefix.clone();
    let handle = std::thread::spawn(move || -> Result<ControllerLog, BusError> {
        let bus = Bus::open(&controller_prefix, controller::CONTROLLER_NODE)?;
        controller::run_node(&bus, core, BUS_TIMEOUT)
    });
    let mut evaluator = Evaluator::new(goal);
    // The sim node's bus outlives the controller's, so the last one out removes the services.
    let (sim_result, sim_bus) = match Bus::open(&prefix, "sim") {
        Ok(bus) => (
            nodes::run_sim_node(
                &bus,
                &mut sim,
                steps,
                &mut evaluator,
                &participants,
                BUS_TIMEOUT,
                progress,
            ),
            Some(bus),
        ),
        Err(e) => (Err(NodeError::from(e)), None),
    };
    let controller_result = handle.join();
    drop(sim_bus);
    // Every node is joined before an error is returned: the bag of a failed run is finished
    // (readable up to the failure), and no thread outlives the run.
    let odometry = odometry.map(odometry::OdometryThread::join).transpose();
    let recorded = recording.map(crate::record::Recording::finish).transpose();
    // A dead controller makes the sim node fail too; which one stopped first only the two
    // errors together can tell (a tick the controller waited for against the one the sim node
    // sent), so both are reported.
    let log = match controller_result.map_err(|_| RunError::ControllerPanic)? {
        Ok(log) => log,
        Err(source) => {
            return Err(RunError::Controller {
                source,
                sim: sim_result.err().map(Box::new),
            });
        }
    };
    let odometry = odometry?;
    let samples = sim_result?;
    let recorded = recorded?;
    let outcome = RunOutcome {
        report: Report {
            odometry,
            ..evaluator.report(setup, &log)
        },
        samples,
        scenario,
    };
    Ok((outcome, recorded))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_controller_failure_reports_the_sim_nodes_failure_beside_it() {
        let timeout = |what: &str| BusError::Timeout {
            what: what.to_owned(),
            timeout: BUS_TIMEOUT,
        };
        let both = RunError::Controller {
            source: timeout("clock tick 8 for controller"),
            sim: Some(Box::new(NodeError::Bus(timeout(
                "participant controller's acknowledgement of tick 7",
            )))),
        };
        assert_eq!(
            both.to_string(),
            "controller node: timed out after 10s waiting for clock tick 8 for controller; the \
             sim node too: bus: timed out after 10s waiting for participant controller's \
             acknowledgement of tick 7"
        );
        let alone = RunError::Controller {
            source: timeout("clock tick 8 for controller"),
            sim: None,
        };
        assert_eq!(
            alone.to_string(),
            "controller node: timed out after 10s waiting for clock tick 8 for controller"
        );
        assert!(both.is_bus_stall() && alone.is_bus_stall());
    }

    #[test]
    fn only_a_node_waiting_on_the_bus_in_vain_is_a_stall() {
        let gone = BusError::Gone {
            what: "clock owner".to_owned(),
        };
        assert!(RunError::SimNode(NodeError::Bus(gone)).is_bus_stall());
        let refused = RunError::Controller {
            source: BusError::Protocol("tick 3 acknowledged during tick 4".to_owned()),
            sim: None,
        };
        assert!(!refused.is_bus_stall());
        assert!(!RunError::ControllerPanic.is_bus_stall());
        let speed = forward_speed(0.0, &RobotGeometry::rosi()).unwrap_err();
        assert!(!RunError::Speed(speed).is_bus_stall());
    }
}
