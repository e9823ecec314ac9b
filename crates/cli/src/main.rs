//! The `robocal` command-line tool: thin glue over the library crates, so that a robot
//! programmer can use them with CSV files and a terminal.
//!
//! Each subcommand lives in its own module under `cmd/` with an `Args` struct (clap derive)
//! and a `run(args) -> anyhow::Result<ExitCode>` function.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[macro_use]
mod stdout;

mod cmd;
mod common;
mod human;

/// Robot kinematics and adaptive robot-program calibration.
#[derive(Debug, Parser)]
#[command(name = "robocal", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Forward kinematics: the TCP pose for a joint vector.
    Fk(cmd::fk::Args),
    /// Manipulability measures for a joint vector.
    Manip(cmd::manip::Args),
    /// Inverse kinematics for a target pose or a CSV of targets.
    Ik(cmd::ik::Args),
    /// Feasibility check of a path (linear moves sampled, closed-loop IK per sample).
    #[command(after_help = cmd::check::EXIT_CODES)]
    Check(cmd::check::Args),
    /// Check and regenerate a path; write joints, poses, report and figures to a directory.
    #[command(after_help = cmd::check::EXIT_CODES)]
    Regenerate(cmd::regenerate::Args),
    /// The whole pipeline: register the work object, transform, check, regenerate, report.
    #[command(after_help = cmd::check::EXIT_CODES)]
    Calibrate(cmd::calibrate::Args),
    /// Choose W0 and mu0 for a robot (and optionally a path).
    Tune(cmd::tune::Args),
    /// Fit the work-object frame (base_from_object) to measured point pairs.
    Register(cmd::register::Args),
    /// Calibrate the tool (TCP) from robot poses touching one fixed point.
    #[command(after_help = cmd::tcp::AFTER_HELP)]
    Tcp(cmd::tcp::Args),
    /// Apply a transform (the base-frame correction, or base_from_object) to every pose of a path.
    Transform(cmd::transform::Args),
    /// The base-frame correction C = base_from_real * inverse(base_from_virtual).
    Compose(cmd::compose::Args),
    /// Robot programs (URScript, KUKA KRL, ABB RAPID, Fanuc LS): show, transform, convert.
    Program(cmd::program::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Temporary outputs are removed if the run is interrupted (SIGINT, SIGTERM, SIGHUP).
    if let Err(err) = robocal_io::install_signal_cleanup() {
        eprintln!("warning: {err}");
    }
    // What is still buffered goes out before the exit, so that a failure to write it is
    // reported like any other.
    let result = run(cli.command).and_then(|code| {
        stdout::flush()?;
        Ok(code)
    });
    match result {
        Ok(code) => code,
        Err(err) => exit_on_error(&err),
    }
}

/// Runs the subcommand.
fn run(command: Command) -> anyhow::Result<ExitCode> {
    match command {
        Command::Fk(args) => cmd::fk::run(args),
        Command::Manip(args) => cmd::manip::run(args),
        Command::Ik(args) => cmd::ik::run(args),
        Command::Check(args) => cmd::check::run(args),
        Command::Regenerate(args) => cmd::regenerate::run(args),
        Command::Calibrate(args) => cmd::calibrate::run(args),
        Command::Tune(args) => cmd::tune::run(args),
        Command::Register(args) => cmd::register::run(args),
        Command::Tcp(args) => cmd::tcp::run(args),
        Command::Transform(args) => cmd::transform::run(args),
        Command::Compose(args) => cmd::compose::run(args),
        Command::Program(args) => cmd::program::run(args),
    }
}

/// Reports a failed run on stderr and gives its exit status: a failed write to stdout as
/// [`stdout_failure`] says, an infeasible path 1, anything else 2.
fn exit_on_error(err: &anyhow::Error) -> ExitCode {
    if let Some(e) = err
        .chain()
        .find_map(|e| e.downcast_ref::<stdout::StdoutError>())
    {
        return stdout_failure(e);
    }
    eprintln!("error: {err:#}");
    if cmd::check::is_infeasibility(err) {
        ExitCode::from(cmd::check::EXIT_INFEASIBLE)
    } else {
        ExitCode::from(2)
    }
}

/// The exit of a run whose output could not be written: quiet on a closed pipe (the reader,
/// e.g. `head`, has what it wanted), an error naming the cause otherwise.
fn stdout_failure(e: &stdout::StdoutError) -> ExitCode {
    if e.is_closed_pipe() {
        ExitCode::SUCCESS
    } else {
        eprintln!("error: {e}");
        ExitCode::from(2)
    }
}
