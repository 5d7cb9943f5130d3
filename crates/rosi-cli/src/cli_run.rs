//! The `run` subcommand: arguments, signals, output and exit status.

use crate::cli_sim::{
    ControllerArg, ParameterFileError, PresetArg, controller_config, odometry_parameters,
};
use clap::Args;
use rosi_cli::live::{self, LiveError, RunOptions};
use rosi_cli::sim::report::TableEntry;
use rosi_driver::{Profile, ProfileError};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Arguments of `rosi-cli run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The robot profile (TOML: topics, DDS domain, QoS, joint signs and offsets, limits;
    /// see crates/rosi-driver/profiles/rosi.toml).
    #[arg(long)]
    profile: PathBuf,
    /// The flipper control law.
    #[arg(long, value_enum, default_value = "pfc")]
    controller: ControllerArg,
    /// The obstacle the sequence is tuned for; `auto` chooses the step's, the rail's or the
    /// drop's table from the robot's 2D laser (its scans on the profile's laser topic) as the
    /// robot approaches each obstacle.
    #[arg(long, value_enum, default_value = "rail")]
    preset: PresetArg,
    /// Forward speed, m/s (default: the thesis' 0.11 for the step and auto, 0.13 for the
    /// rail).
    #[arg(long, allow_negative_numbers = true)]
    speed: Option<f64>,
    /// A controller configuration (TOML with [pfc], [qp], [sequence], [drive] and [choice];
    /// see rosi-pfc) instead of the preset's.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Record every bus topic into this MCAP bag (ROS 2 compatible; finished on SIGINT or
    /// SIGTERM after the final zero speeds; see `rosi-cli bag info` and `rosi-cli replay`).
    #[arg(long)]
    record: Option<PathBuf>,
    /// The odometry's parameters (TOML; see rosi_odom::config3d), recorded in the bag's run
    /// description.
    #[arg(long)]
    odom_config: Option<PathBuf>,
}

/// Why `run` could not run.
#[derive(Debug, thiserror::Error)]
pub enum RunCommandError {
    /// The profile could not be used.
    #[error(transparent)]
    Profile(#[from] ProfileError),
    /// A parameter file could not be used.
    #[error(transparent)]
    Parameters(#[from] ParameterFileError),
    /// The signal handler could not be installed.
    #[error("cannot handle SIGINT/SIGTERM: {0}")]
    Signal(#[from] ctrlc::Error),
    /// The run failed.
    #[error(transparent)]
    Live(#[from] LiveError),
}

/// Runs `rosi-cli run` until SIGINT or SIGTERM.
pub fn run(args: &RunArgs) -> Result<(), RunCommandError> {
    rosi_driver::logging::init_stderr(log::Level::Info);
    let profile = Profile::load(&args.profile)?;
    let config = controller_config(args.config.as_deref())?;
    let odometry = odometry_parameters(args.odom_config.as_deref())?.unwrap_or_default();
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst))?;
    let options = RunOptions {
        controller: args.controller.into(),
        preset: args.preset.into(),
        speed: args.speed,
        config,
        record: args.record.clone(),
        odometry,
    };
    let summary = live::run(&profile, &options, &stop)?;
    let c = summary.controller;
    println!("{}", summary.driver);
    println!(
        "controller: {} periods, {} held for telemetry, {} overruns, {} step errors, {} transitions, \
         {} levellings, {} rear climbs",
        c.periods,
        c.held,
        c.overruns,
        summary.log.step_errors,
        summary.log.transitions.len(),
        summary.log.levellings.len(),
        summary.log.rear_climbs.len()
    );
    for record in &summary.log.tables {
        println!("sequence table: {}", TableEntry::from(record));
    }
    let o = &summary.odometry;
    println!(
        "odometry: {} revolutions, {} estimates, {} non-finite points dropped",
        o.revolutions, o.estimates, o.non_finite_points
    );
    if let Some(scale) = o.wheel_scale {
        println!("odometry: wheel scale {scale:.4} at the end");
    }
    if let Some(recording) = &summary.recording {
        print!("{recording}");
    }
    eprintln!("rosi-cli run: stopped, zero speeds sent");
    Ok(())
}
