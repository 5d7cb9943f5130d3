//! The `bag` and `replay` subcommands: arguments, output and exit status.

use crate::cli_sim::{
    ControllerArg, ParameterFileError, PresetArg, controller_config, odometry_parameters,
};
use clap::{Args, Subcommand};
use rosi_bag::Bag;
use rosi_cli::bag_states::state_timeline;
use rosi_cli::record::RecordedRun;
use rosi_cli::replay::{Pacing, ReplayOptions, replay};
use rosi_cli::sim::mission::SpeedError;
use std::path::{Path, PathBuf};

/// Arguments of `rosi-cli bag`.
#[derive(Debug, Args)]
pub struct BagArgs {
    #[command(subcommand)]
    command: BagCommand,
}

#[derive(Debug, Subcommand)]
enum BagCommand {
    /// Topics, types, message counts and duration of a bag (every chunk is read and checked).
    Info {
        /// The bag.
        file: PathBuf,
        /// Read an unfinished bag (after a crash) up to its last complete chunk.
        #[arg(long)]
        recover: bool,
    },
    /// The controller's negotiation states in a bag (`/rosi/controller_status`): each change
    /// with its time from the bag's start, as a run over DDS or on the robot went.
    States {
        /// The bag.
        file: PathBuf,
        /// Read an unfinished bag (after a crash) up to its last complete chunk.
        #[arg(long)]
        recover: bool,
    },
    /// Write the messages of a rosbag2 SQLite bag (`.db3`, what `ros2 bag record` wrote before
    /// Iron, as on a Humble robot) into an MCAP bag, for `replay` and ROS 2 tools.
    Import {
        /// A `.db3` file, or the folder of a split recording's.
        input: PathBuf,
        /// The MCAP bag to write (not overwritten).
        output: PathBuf,
    },
    /// Rewrite a bag, finished or not (after a crash), into a finished one: every message up
    /// to the last complete chunk.
    Recover {
        /// The damaged bag.
        input: PathBuf,
        /// The finished bag to write.
        output: PathBuf,
    },
}

/// Arguments of `rosi-cli replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The bag: of `rosi-cli sim --record` or `run --record`, of ROS 2 tools with the bus
    /// topics, or recorded from the robot's own topics (`ros2 bag record` on the robot), read
    /// through --profile.
    file: PathBuf,
    /// Replay at this multiple of the recorded speed.
    #[arg(
        long,
        default_value_t = 1.0,
        conflicts_with = "fast",
        allow_negative_numbers = true
    )]
    rate: f64,
    /// Replay as fast as the controller answers (lock-step).
    #[arg(long)]
    fast: bool,
    /// Report per topic the largest difference between the recomputed and the recorded
    /// commands, controller status and odometry; exit status 1 unless all are bit-exact.
    #[arg(long)]
    compare: bool,
    /// Record the replay into this bag.
    #[arg(long)]
    record: Option<PathBuf>,
    /// Do not run the odometry node on the bag's VLP-16 clouds (it runs when there are any).
    #[arg(long)]
    no_odom: bool,
    /// The robot profile through whose topics a bag recorded from the robot's own topics is
    /// read, as the bridge reads them (default: the shipped ROSI profile).
    #[arg(long)]
    profile: Option<PathBuf>,
    /// For a bag without a run description (of ROS 2 tools, or recorded from the robot's own
    /// topics): the flipper control law, as `rosi-cli run` takes it (default pfc; the run
    /// without any of these five: `sim --scenario rail`'s).
    #[arg(long, value_enum)]
    controller: Option<ControllerArg>,
    /// For a bag without a run description: the sequence table, as `rosi-cli run` takes it
    /// (default rail).
    #[arg(long, value_enum)]
    preset: Option<PresetArg>,
    /// For a bag without a run description: the forward speed, m/s (default the preset's).
    #[arg(long, allow_negative_numbers = true)]
    speed: Option<f64>,
    /// For a bag without a run description: a controller configuration (TOML, see rosi-pfc)
    /// instead of the preset's.
    #[arg(long)]
    config: Option<PathBuf>,
    /// For a bag without a run description: the odometry's parameters (TOML; see
    /// rosi_odom::config3d) for its clouds, instead of the defaults.
    #[arg(long)]
    odom_config: Option<PathBuf>,
}

impl ReplayArgs {
    /// The run of `--controller`, `--preset`, `--speed`, `--config` and `--odom-config`, if
    /// any is given.
    fn run(&self) -> Result<Option<RecordedRun>, BagCommandError> {
        if self.controller.is_none()
            && self.preset.is_none()
            && self.speed.is_none()
            && self.config.is_none()
            && self.odom_config.is_none()
        {
            return Ok(None);
        }
        let run = RecordedRun::live(
            self.controller.unwrap_or(ControllerArg::Pfc).into(),
            self.preset.unwrap_or(PresetArg::Rail).into(),
            self.speed,
            controller_config(self.config.as_deref())?,
            odometry_parameters(self.odom_config.as_deref())?.unwrap_or_default(),
        )?;
        Ok(Some(run))
    }
}

/// Why a bag command failed.
#[derive(Debug, thiserror::Error)]
pub enum BagCommandError {
    /// The bag.
    #[error(transparent)]
    Bag(#[from] rosi_bag::BagError),
    /// The replay.
    #[error(transparent)]
    Replay(#[from] rosi_cli::replay::ReplayError),
    /// A bad argument.
    #[error("{0}")]
    Argument(String),
    /// A parameter file could not be used.
    #[error(transparent)]
    Parameters(#[from] ParameterFileError),
    /// The `--speed` is not one ROSI can drive.
    #[error("--speed: {0}")]
    Speed(#[from] SpeedError),
}

/// Opens the bag at `file`, an unfinished one up to its last complete chunk with `recover`.
fn open(file: &Path, recover: bool) -> Result<Bag, rosi_bag::BagError> {
    if recover {
        Bag::open_recovering(file)
    } else {
        Bag::open(file)
    }
}

/// Runs `rosi-cli bag ...`.
pub fn bag(args: &BagArgs) -> Result<bool, BagCommandError> {
    match &args.command {
        BagCommand::Info { file, recover } => print!("{}", open(file, *recover)?.info()?),
        BagCommand::States { file, recover } => {
            println!("{}", state_timeline(&open(file, *recover)?)?);
        }
        BagCommand::Import { input, output } => {
            let counts = rosi_bag::rosbag2::import_sqlite(input, output)?;
            println!(
                "imported {} messages on {} topics into {}",
                counts.values().sum::<u64>(),
                counts.len(),
                output.display(),
            );
        }
        BagCommand::Recover { input, output } => {
            let (counts, finished) = rosi_bag::recover(input, output)?;
            println!(
                "wrote {} messages on {} topics into {}{}",
                counts.values().sum::<u64>(),
                counts.len(),
                output.display(),
                if finished {
                    " (the input was finished already)"
                } else {
                    ""
                }
            );
        }
    }
    Ok(true)
}

/// Runs `rosi-cli replay`; with `--compare`, returns whether everything was bit-exact.
pub fn replay_command(args: &ReplayArgs) -> Result<bool, BagCommandError> {
    if !(args.rate.is_finite() && args.rate > 0.0) {
        return Err(BagCommandError::Argument(format!(
            "--rate {} must be a positive finite number (or --fast: as fast as it runs)",
            args.rate
        )));
    }
    let options = ReplayOptions {
        pacing: if args.fast {
            Pacing::Fast
        } else {
            Pacing::Rate(args.rate)
        },
        compare: args.compare,
        record: args.record.clone(),
        odometry: !args.no_odom,
        profile: args.profile.clone(),
        run: args.run()?,
        ..ReplayOptions::fast(&args.file)
    };
    let report = replay(&options)?;
    print!("{report}");
    Ok(report.identical())
}
