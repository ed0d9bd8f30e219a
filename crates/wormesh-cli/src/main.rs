//! `wormesh`: the command-line program of the wormesh toolkit. It parses, calls the
//! library crates and prints; the work is in `wormesh-study` (docs/architecture.md).

mod args;
mod commands;
mod progress;
mod say;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Flatworm-like mesh robots (WORMESH-II): formations, gaits, kinematics, simulation.
#[derive(Debug, Parser)]
#[command(name = "wormesh", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Predict a gait's motion with the locomotion kinematics (Eqs. 2-9).
    Predict(commands::predict::Args),
    /// Gaits: show one as the paper's per-JM tables, or write its joint targets.
    #[command(subcommand)]
    Gait(commands::gait::GaitCommand),
    /// List the gait presets (the paper's gaits).
    Presets(commands::gait::PresetsArgs),
    /// Solve the mesh shape (closed loops) of a gait over one cycle.
    Shape(commands::shape::Args),
    /// Simulate a gait with ground contact (the shape-driven or the joint-level rapier engine).
    Simulate(commands::simulate::Args),
    /// Run every paper case, check the claims C1-C7, write report.md and plots.
    Reproduce(commands::reproduce::Args),
    /// Sweep a grid of gait parameters in parallel; CSV and a Fig. 9f-style map.
    Sweep(commands::sweep::Args),
    /// Optimise gait parameters for an objective with CMA-ES; the best gait as a TOML.
    Optimise(commands::optimise::Args),
    /// Calibrate the kinematic model to an engine, or the engine to the prototype.
    #[command(subcommand)]
    Calibrate(commands::calibrate::CalibrateCommand),
    /// Follow a path (square, circle, figure8, slalom or a waypoint file) in closed loop.
    Follow(commands::steer::FollowArgs),
    /// Go to a goal X_MM Y_MM (ground frame at the start) in closed loop.
    Goto(commands::steer::GotoArgs),
    /// The gait controller: measure its velocity table with an engine.
    #[command(subcommand)]
    Control(commands::steer::ControlCommand),
    /// Export the robot to MuJoCo (MJCF) or URDF.
    #[command(subcommand)]
    Export(commands::export::ExportCommand),
    /// Drive the real robot over CAN: send a gait, start, stop, monitor.
    #[command(subcommand)]
    Robot(commands::robot::RobotCommand),
}

/// Most threads `RAYON_NUM_THREADS` may ask of the parallel sweeps.
const MOST_THREADS: usize = 1024;

/// `RAYON_NUM_THREADS`, when set, checked before any work: rayon ignores a value it cannot
/// read (one thread per core instead) and panics starting a huge number of threads.
fn check_thread_count() -> anyhow::Result<()> {
    let Some(value) = std::env::var_os("RAYON_NUM_THREADS") else {
        return Ok(());
    };
    let text = value.to_string_lossy();
    match text.trim().parse::<usize>() {
        Ok(n) if n <= MOST_THREADS => Ok(()),
        _ => anyhow::bail!(
            "environment variable `RAYON_NUM_THREADS` = {text:?} is out of range: allowed a \
             whole number of threads in 1..={MOST_THREADS} (0 or unset: one per core)"
        ),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = check_thread_count().and_then(|()| match cli.command {
        Command::Predict(args) => commands::predict::run(&args),
        Command::Gait(cmd) => commands::gait::run(&cmd),
        Command::Presets(args) => commands::gait::presets(&args),
        Command::Shape(args) => commands::shape::run(&args),
        Command::Simulate(args) => commands::simulate::run(&args),
        Command::Reproduce(args) => commands::reproduce::run(&args),
        Command::Sweep(args) => commands::sweep::run(&args),
        Command::Optimise(args) => commands::optimise::run(&args),
        Command::Calibrate(cmd) => commands::calibrate::run(&cmd),
        Command::Follow(args) => commands::steer::run_follow(&args),
        Command::Goto(args) => commands::steer::run_goto(&args),
        Command::Control(cmd) => commands::steer::run_control(&cmd),
        Command::Export(cmd) => commands::export::run(&cmd),
        Command::Robot(cmd) => commands::robot::run(&cmd),
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // The reader of standard output stopped early (`| head`): nothing is wrong.
        Err(e) if e.is::<say::Closed>() => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            // Stopped by Ctrl-C or SIGTERM, finished results kept: the shells' 128 + SIGINT.
            let interrupted = matches!(
                e.downcast_ref::<wormesh_study::StudyError>(),
                Some(wormesh_study::StudyError::Interrupted(_))
            );
            ExitCode::from(if interrupted { 130 } else { 1 })
        }
    }
}
