//! `rosi-cli`: the command line of the ROSI framework.
//!
//! Subcommands: `model` loads and validates a robot model and prints its geometry; `sim` runs
//! the simulator and the controller in closed loop over the bus ([`rosi_cli::sim`]; with
//! `--ros2` behind the robot's ROS 2 interface, with `--odom` the 3D odometry node, with
//! `--record` into an MCAP bag); `run` runs the driver bridge, the controller and the odometry
//! against a ROS 2 robot ([`rosi_cli::live`]); `replay` re-runs the controller on a bag and
//! `bag` inspects and recovers bags; `odom` runs 2D scan-matching odometry on a Carmen log.

mod cli_bag;
mod cli_run;
mod cli_sim;

use clap::{Parser, Subcommand};
use rosi_kinematics::{ModuleId, RobotGeometry};
use rosi_odom::config::Parameters;
use rosi_odom::odom2d::{MotionPrior2, Odometry2dConfig};
use rosi_odom::run2d::ClfOdometryOptions;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "rosi-cli", version, about = "The ROSI flipper-robot framework")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Load and validate a robot model (the bundled assets/rosi.urdf by default) and print it.
    Model {
        /// A URDF file to check instead of the bundled model.
        #[arg(long)]
        urdf: Option<PathBuf>,
    },
    /// Run a scenario in closed loop: the simulator and the controller over the bus in
    /// lock-step; exit status 1 when the run fails its success criteria.
    Sim(cli_sim::SimArgs),
    /// Run the driver bridge and the controller against a ROS 2 robot (the profile's topics),
    /// free-running, until SIGINT or SIGTERM, which send zero speeds before exiting.
    Run(cli_run::RunArgs),
    /// Look into an MCAP bag (`info`), or finish a bag left unfinished by a crash (`recover`).
    Bag(cli_bag::BagArgs),
    /// Replay a bag's sensor topics onto the bus and run the controller on them; `--compare`
    /// reports the differences from the recorded commands.
    Replay(cli_bag::ReplayArgs),
    /// Run 2D scan-matching odometry on a Carmen log (.clf or .clf.bz2) and write the TUM
    /// trajectories (scan matching and wheel odometry) and the relations metric into a folder.
    Odom {
        /// The Carmen log.
        #[arg(long)]
        input: PathBuf,
        /// Output folder (created if needed).
        #[arg(long)]
        out: PathBuf,
        /// Ground-truth relations (default: `<log stem>.relations` beside the log, if present).
        #[arg(long)]
        relations: Option<PathBuf>,
        /// The odometry's parameters (TOML; see rosi_odom::config2d; default: the built-in
        /// ones).
        #[arg(long)]
        config: Option<PathBuf>,
        /// The motion prior of each match (default: the parameters' `prior`, the wheels).
        #[arg(long, value_enum)]
        prior: Option<PriorArg>,
        /// Use the parameters' `laser_offset` as given; by default the wheel prior's laser
        /// offset is measured from the log.
        #[arg(long)]
        keep_laser_offset: bool,
    },
}

/// The motion prior of `rosi-cli odom`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum PriorArg {
    /// The wheel odometry (scan matching alone where the log has none).
    Wheel,
    /// Scan matching alone: the last estimated velocity, held constant.
    ConstantVelocity,
}

fn main() -> ExitCode {
    end_on_broken_pipe();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Model { urdf } => model(urdf).map(|()| true),
        Command::Sim(args) => cli_sim::sim(&args).map_err(Into::into),
        Command::Run(args) => cli_run::run(&args).map(|()| true).map_err(Into::into),
        Command::Bag(args) => cli_bag::bag(&args).map_err(Into::into),
        Command::Replay(args) => cli_bag::replay_command(&args).map_err(Into::into),
        Command::Odom {
            input,
            out,
            relations,
            config,
            prior,
            keep_laser_offset,
        } => {
            let options = OdomOptions {
                config,
                prior,
                keep_laser_offset,
            };
            odom(input, out, relations, options).map(|()| true)
        }
    };
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("rosi-cli: {e}");
            ExitCode::from(2)
        }
    }
}

/// Gives SIGPIPE back its default action, ending the process, as for any Unix tool: so that
/// `rosi-cli bag info x.mcap | head -3` ends quietly when `head` closes the pipe, where
/// `println!` would panic (the Rust runtime ignores SIGPIPE, which turns it into an error on
/// every write). Every report is printed after its run has finished and left the bus; the bus
/// and DDS use datagram sockets, which do not raise SIGPIPE.
fn end_on_broken_pipe() {
    // SAFETY: called first in `main`, before any other thread exists; `SIG_DFL` is a valid
    // disposition for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// The parameter options of `rosi-cli odom`.
struct OdomOptions {
    config: Option<PathBuf>,
    prior: Option<PriorArg>,
    keep_laser_offset: bool,
}

fn odom(
    input: PathBuf,
    out: PathBuf,
    relations: Option<PathBuf>,
    options: OdomOptions,
) -> Result<(), Box<dyn std::error::Error>> {
    let mut config = match &options.config {
        Some(path) => Odometry2dConfig::from_file(path)
            .map_err(|e| cli_sim::file_argument_error("--config", path, &e))?,
        None => Odometry2dConfig::default(),
    };
    if let Some(prior) = options.prior {
        config.prior = match prior {
            PriorArg::Wheel => MotionPrior2::WheelOdometry,
            PriorArg::ConstantVelocity => MotionPrior2::ConstantVelocity,
        };
    }
    let options = ClfOdometryOptions {
        config,
        relations,
        keep_laser_offset: options.keep_laser_offset,
    };
    let report = rosi_odom::run2d::run_clf_odometry(&input, &out, &options)?;
    print!("{report}");
    Ok(())
}

fn model(urdf: Option<PathBuf>) -> Result<(), Box<dyn std::error::Error>> {
    let g = match urdf {
        Some(path) => RobotGeometry::from_urdf_file(path)?,
        None => RobotGeometry::rosi(),
    };
    println!("robot `{}`: mass {:.1} kg", g.name, g.mass);
    let c = &g.chassis.size;
    println!("chassis box {:.3} x {:.3} x {:.3} m", c.x, c.y, c.z);
    println!(
        "pivots L = {:.4} m, W = {:.4} m; flipper length d = {:.3} m; wheel radius {:.4} m (effective {:.4} m), track {:.3} m",
        g.pivot_length(),
        g.pivot_width(),
        g.flipper_length,
        g.wheel_radius,
        g.drive.effective_wheel_radius,
        g.track_width()
    );
    let l = g.flipper_limits();
    println!(
        "flipper limits {:.1} .. {:.1} deg, {:.1} deg/s; skid-steer lambda {}, y_icr {} m; max speed {} m/s",
        l.lower.to_degrees(),
        l.upper.to_degrees(),
        l.velocity.to_degrees(),
        g.drive.lambda,
        g.drive.y_icr,
        g.drive.max_linear_speed
    );
    for id in ModuleId::ALL {
        let m = g.module(id);
        println!(
            "module {} {:?}: pivot ({:+.4}, {:+.4}, {:+.4}) m",
            id.number(),
            id,
            m.pivot.x,
            m.pivot.y,
            m.pivot.z
        );
    }
    Ok(())
}
