//! The `sim` subcommand: arguments, output and exit status.

use clap::{Args, ValueEnum};
use rosi_cli::live::Preset;
use rosi_cli::sim::odometry::OdometrySetup;
use rosi_cli::sim::{
    ControllerKind, RunConfig, RunError, plots, ros2, run::run_recording, sweep, trace,
};
use rosi_odom::config::Parameters;
use rosi_odom::odom3d::Odometry3dConfig;
use rosi_pfc::{Config, ConfigError};
use rosi_sim::{FlipperDrive, ScenarioKind};
use std::path::{Path, PathBuf};

/// The scenarios on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ScenarioArg {
    /// Flat ground: drive 2 m.
    Flat,
    /// The 0.14 m step.
    Step,
    /// The 0.18 m AS68 rail.
    Rail,
    /// Down the 0.14 m edge of a platform.
    Drop,
    /// The inspection hall: to the inspection point over the rail and back.
    Inspection,
}

impl From<ScenarioArg> for ScenarioKind {
    fn from(s: ScenarioArg) -> Self {
        match s {
            ScenarioArg::Flat => ScenarioKind::Flat,
            ScenarioArg::Step => ScenarioKind::Step,
            ScenarioArg::Rail => ScenarioKind::Rail,
            ScenarioArg::Drop => ScenarioKind::Drop,
            ScenarioArg::Inspection => ScenarioKind::Inspection,
        }
    }
}

/// The controllers on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ControllerArg {
    /// Predictive Functional Control.
    Pfc,
    /// The constrained predictive controller (clarabel).
    Qp,
}

impl From<ControllerArg> for ControllerKind {
    fn from(c: ControllerArg) -> Self {
        match c {
            ControllerArg::Pfc => ControllerKind::Pfc,
            ControllerArg::Qp => ControllerKind::Qp,
        }
    }
}

/// The simulated flipper drives on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FlipperDriveArg {
    /// The joint's velocity motor alone: a loaded flipper creeps, up to 0.03 rad/s commanded
    /// to stop.
    Motor,
    /// A geared servo's position loop on top: each flipper held at its commanded speeds
    /// integrated, without the creep (the README's figures are taken with it).
    Servo,
}

impl From<FlipperDriveArg> for FlipperDrive {
    fn from(d: FlipperDriveArg) -> Self {
        match d {
            FlipperDriveArg::Motor => FlipperDrive::Motor,
            FlipperDriveArg::Servo => FlipperDrive::Servo,
        }
    }
}

/// The presets on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PresetArg {
    /// The 0.14 m step's table.
    Step,
    /// The 0.18 m AS68 rail's table.
    Rail,
    /// The table made for steps of 0.22-0.28 m: the step's with the rear flippers turned to
    /// climb the face, without its levelling (`auto` chooses the step's for those now).
    HighStep,
    /// The step's (up to 0.28 m), the rail's or the drop's table, chosen from the 2D laser's
    /// profile of the obstacle ahead (the rail's until then); a higher obstacle is refused.
    Auto,
}

impl From<PresetArg> for Preset {
    fn from(p: PresetArg) -> Self {
        match p {
            PresetArg::Step => Preset::Step,
            PresetArg::Rail => Preset::Rail,
            PresetArg::HighStep => Preset::HighStep,
            PresetArg::Auto => Preset::Auto,
        }
    }
}

/// Arguments of `rosi-cli sim`.
#[derive(Debug, Args)]
pub struct SimArgs {
    /// The world to drive in.
    #[arg(long, value_enum, default_value = "rail")]
    scenario: ScenarioArg,
    /// Noise seed of the simulator.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Forward speed, m/s (default: the thesis' 0.11 on the step, 0.13 otherwise).
    #[arg(long, allow_negative_numbers = true)]
    speed: Option<f64>,
    /// The flipper control law.
    #[arg(long, value_enum, default_value = "pfc")]
    controller: ControllerArg,
    /// A controller configuration (TOML with [pfc], [qp], [sequence], [drive] and
    /// [choice]; see rosi-pfc).
    #[arg(long)]
    config: Option<PathBuf>,
    /// The sequence table (default: the scenario's: the step's on the step and flat ground,
    /// `auto` on the drop, which only the laser sees coming, the rail's otherwise); `auto`
    /// chooses it from the 2D laser (turned on) as the robot approaches each obstacle.
    #[arg(long, value_enum, conflicts_with = "config")]
    preset: Option<PresetArg>,
    /// Obstacle height, m (default: the scenario's).
    #[arg(long, allow_negative_numbers = true)]
    height: Option<f64>,
    /// Friction coefficient of the ground and the obstacles against the tracks, in (0, 2]
    /// (default 0.9, rubber on concrete or steel; an oily steel rail is nearer 0.3-0.5).
    #[arg(long, allow_negative_numbers = true)]
    friction: Option<f64>,
    /// How the simulated flippers follow their speed commands.
    #[arg(long, value_enum, default_value_t = FlipperDriveArg::Servo)]
    flipper_drive: FlipperDriveArg,
    /// Write the plots (lift.png, control.png, error.png, trajectory.png) and the recorded
    /// control periods (trace.csv) into this directory (one run: not with --sweep).
    #[arg(long, conflicts_with = "sweep")]
    out: Option<PathBuf>,
    /// Apply the seeded variation of --seed (height, speed, friction, IMU noise and bias),
    /// as case --seed of a sweep; --height, --speed and --friction, if given, stay fixed.
    #[arg(long)]
    vary: bool,
    /// Run this many seeded variations (seeds --seed, --seed + 1, ...) on every core and
    /// report their statistics; --height, --speed and --friction, if given, stay fixed.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    sweep: Option<usize>,
    /// Print the report as one JSON object instead of the summary.
    #[arg(long)]
    json: bool,
    /// Put the simulated robot behind the ROS 2 interface of --profile, paced to real time,
    /// for a controller over DDS (`rosi-cli run`) instead of the lock-step one.
    #[arg(long, conflicts_with = "sweep")]
    ros2: bool,
    /// Record every bus topic into this MCAP bag (ROS 2 compatible; see `rosi-cli bag info`
    /// and `rosi-cli replay`).
    #[arg(long, conflicts_with_all = ["sweep", "ros2"])]
    record: Option<PathBuf>,
    /// Run the 3D LiDAR odometry node on the simulated VLP-16 (turned on) and report its
    /// errors against the ground truth; with --out, write odometry.tum and ground_truth.tum.
    #[arg(long, conflicts_with_all = ["sweep", "ros2"])]
    odom: bool,
    /// The odometry's parameters (TOML; see rosi_odom::config3d), recorded in the bag's run
    /// description; implies --odom.
    #[arg(long, conflicts_with_all = ["sweep", "ros2"])]
    odom_config: Option<PathBuf>,
    /// The robot profile of --ros2 (default: the shipped ROSI profile).
    #[arg(long, requires = "ros2")]
    profile: Option<PathBuf>,
}

/// Why `sim` could not run.
#[derive(Debug, thiserror::Error)]
pub enum SimCommandError {
    /// A parameter file could not be used.
    #[error(transparent)]
    Parameters(#[from] ParameterFileError),
    /// The output directory could not be written.
    #[error("{path}: {source}")]
    Output {
        /// The file or directory.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// `--height` was given for flat ground, which has no obstacle.
    #[error("--height: the flat scenario has no obstacle to set the height of")]
    HeightOnFlat,
    /// A plot could not be written.
    #[error(transparent)]
    Plot(#[from] plots::PlotError),
    /// The run failed to carry out.
    #[error(transparent)]
    Run(#[from] RunError),
}

/// Runs `rosi-cli sim`; returns whether the run succeeded.
pub fn sim(args: &SimArgs) -> Result<bool, SimCommandError> {
    if args.height.is_some() && args.scenario == ScenarioArg::Flat {
        return Err(SimCommandError::HeightOnFlat);
    }
    if let Some(dir) = &args.out {
        // Before the run, so that a run is not lost to an output folder it cannot write.
        create_folder(dir).map_err(|source| SimCommandError::Output {
            path: dir.clone(),
            source,
        })?;
    }
    let config = controller_config(args.config.as_deref())?
        .or_else(|| args.preset.map(|p| Preset::from(p).config()));
    let run_config = RunConfig {
        seed: args.seed,
        speed: args.speed,
        config,
        height: args.height,
        friction: args.friction,
        flipper_drive: args.flipper_drive.into(),
        record: args.record.clone(),
        odometry: odometry_setup(args)?,
        ..RunConfig::new(args.scenario.into(), args.controller.into())
    };
    let wall = std::time::Instant::now();
    if let Some(n) = args.sweep {
        let threads = std::thread::available_parallelism().map_or(1, usize::from);
        let bar = std::sync::Mutex::new(Progress::new(!args.json, n as f64, "runs"));
        let report = sweep::sweep(&run_config, n, threads, &|done| {
            if let Ok(mut bar) = bar.lock() {
                bar.set(done as f64);
            }
        });
        if let Ok(mut bar) = bar.lock() {
            bar.finish();
        }
        let report = report?;
        if args.json {
            println!("{}", serde_json::to_string(&report).unwrap_or_default());
        } else {
            print!("{}", report.summary());
            println!(
                "  wall time {:.2} s on {threads} threads",
                wall.elapsed().as_secs_f64()
            );
        }
        return Ok(report.successes == report.runs);
    }
    let run_config = if args.vary {
        sweep::case(&run_config, args.seed)
    } else {
        run_config
    };
    let limit = run_config.time_limit_s();
    let mut bar = Progress::new(!args.json, limit, "s simulated");
    let mut recording = None;
    let outcome = if args.ros2 {
        rosi_driver::logging::init_stderr(log::Level::Info);
        ros2::run(&run_config, args.profile.as_deref(), &mut |t| bar.set(t))
    } else {
        run_recording(&run_config, &mut |t| bar.set(t)).map(|(outcome, r)| {
            recording = r;
            outcome
        })
    };
    bar.finish();
    let outcome = outcome?;
    let report = &outcome.report;
    if let Some(dir) = &args.out {
        let output = |path: &std::path::Path| {
            let path = path.to_path_buf();
            move |source| SimCommandError::Output { path, source }
        };
        let csv = dir.join("trace.csv");
        trace::write_csv(&csv, &outcome.samples).map_err(output(&csv))?;
        if let Some(odometry) = &report.odometry {
            odometry
                .write_tum(dir)
                .map_err(|(path, source)| SimCommandError::Output { path, source })?;
        }
        plots::write_plots(
            dir,
            &outcome.samples,
            &outcome.scenario,
            &rosi_kinematics::RobotGeometry::rosi(),
        )?;
    }
    if args.json {
        println!("{}", report.to_json());
    } else {
        print!("{}", report.summary());
        println!("  wall time {:.2} s", wall.elapsed().as_secs_f64());
        if let Some(recording) = &recording {
            print!("{recording}");
        }
    }
    Ok(report.success)
}

/// Wall time after which a progress bar appears.
const PROGRESS_AFTER: std::time::Duration = std::time::Duration::from_secs(2);

/// A progress bar on stderr that appears only once a run has taken [`PROGRESS_AFTER`] of wall
/// time (and never when disabled, e.g. with `--json`).
struct Progress {
    enabled: bool,
    total: f64,
    unit: &'static str,
    start: std::time::Instant,
    bar: Option<indicatif::ProgressBar>,
}

impl Progress {
    fn new(enabled: bool, total: f64, unit: &'static str) -> Self {
        Self {
            enabled,
            total,
            unit,
            start: std::time::Instant::now(),
            bar: None,
        }
    }

    /// Shows progress `done` out of the total.
    fn set(&mut self, done: f64) {
        if !self.enabled || (self.bar.is_none() && self.start.elapsed() < PROGRESS_AFTER) {
            return;
        }
        let (total, unit) = (self.total, self.unit);
        let bar = self.bar.get_or_insert_with(|| {
            let bar = indicatif::ProgressBar::new(total.ceil() as u64);
            let style = indicatif::ProgressStyle::with_template(&format!(
                "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {unit}"
            ))
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
            bar.set_style(style);
            bar
        });
        bar.set_position(done as u64);
    }

    /// Removes the bar.
    fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

/// Creates the folder `dir` if needed; a file of that name is an error that says so.
fn create_folder(dir: &std::path::Path) -> std::io::Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::AlreadyExists,
            "a file, not a folder",
        ));
    }
    std::fs::create_dir_all(dir)
}

/// The odometry node of `--odom` or `--odom-config`: ROSI's, with the file's parameters.
fn odometry_setup(args: &SimArgs) -> Result<Option<OdometrySetup>, SimCommandError> {
    let parameters = odometry_parameters(args.odom_config.as_deref())?;
    if !args.odom && parameters.is_none() {
        return Ok(None);
    }
    let mut setup = OdometrySetup::for_geometry(&rosi_kinematics::RobotGeometry::rosi());
    setup.node.odometry = parameters.unwrap_or_default();
    Ok(Some(setup))
}

/// The message of a file argument's error: `"{flag} {path}: {error}"`, or `"{flag}: {error}"`
/// where the error names the file already (one that could not be read), so that the file is
/// named once.
pub fn file_argument_error(flag: &str, path: &Path, error: &dyn std::fmt::Display) -> String {
    let message = error.to_string();
    if message.contains(&path.display().to_string()) {
        format!("{flag}: {message}")
    } else {
        format!("{flag} {}: {message}", path.display())
    }
}

/// A parameter file of the command line that could not be used, named with its flag.
#[derive(Debug, thiserror::Error)]
pub enum ParameterFileError {
    /// `--config`: the controller configuration.
    #[error("{}", file_argument_error("--config", path, source))]
    Controller {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        source: ConfigError,
    },
    /// `--odom-config`: the odometry's parameters.
    #[error("{}", file_argument_error("--odom-config", path, source))]
    Odometry {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        source: rosi_odom::config::OdomConfigError,
    },
}

/// The controller configuration of `--config` at `path`, if given.
pub fn controller_config(path: Option<&Path>) -> Result<Option<Config>, ParameterFileError> {
    path.map(|path| {
        Config::from_file(path).map_err(|source| ParameterFileError::Controller {
            path: path.to_path_buf(),
            source,
        })
    })
    .transpose()
}

/// The odometry's parameters of `--odom-config` at `path`, if given.
pub fn odometry_parameters(
    path: Option<&Path>,
) -> Result<Option<Odometry3dConfig>, ParameterFileError> {
    path.map(|path| {
        Odometry3dConfig::from_file(path).map_err(|source| ParameterFileError::Odometry {
            path: path.to_path_buf(),
            source,
        })
    })
    .transpose()
}
