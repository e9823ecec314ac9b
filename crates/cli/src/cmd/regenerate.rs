//! `robocal regenerate`: the check plus the regenerated path and all outputs in a directory.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;

use crate::human::HumanReport;

use super::check::{CheckOptions, exit_code, write_outputs};

/// Arguments of `robocal regenerate`.
///
/// Writes joints.csv, poses.csv, regenerated_path.csv, report.json, report.md, report.html
/// and the figures (figure-path, figure-deviation, figure-joints, figure-manipulability, each
/// as .svg and .png) into --out, all or nothing.
///
/// Exit codes: 0 feasible as programmed; 3 not feasible as programmed, but regenerated within
/// the allowed deviation (the outputs are usable); 1 infeasible (also an unreachable first
/// waypoint); 2 bad input.
#[derive(Debug, clap::Args)]
#[command(mut_arg("robot", |a| a.required_unless_present("cell").help(
    "Robot: built-in name (indy7, ur5e, puma560, panda, kr6_r900, irb120, lrmate200id) or a \
     .toml / .urdf model file (default: the --cell file's)"
)))]
pub(crate) struct Args {
    #[command(flatten)]
    robot: crate::common::RobotArg,
    /// Path CSV, robot base frame unless --path-frame object:
    /// `x,y,z,u,v,w[,move][,tag][,speed]` (default: the --cell file's `path`).
    #[arg(long)]
    path: Option<PathBuf>,
    #[command(flatten)]
    cell: super::cellargs::CellArgs,
    #[command(flatten)]
    tool: crate::common::ToolArg,
    /// Output directory (created if missing).
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    check: CheckOptions,
}

/// Runs `robocal regenerate`.
pub(crate) fn run(args: Args) -> Result<ExitCode> {
    let flags = super::cellargs::Flags {
        robot: &args.robot,
        tool: &args.tool,
        path: args.path.as_deref(),
        program: None,
    };
    let setup = args.cell.setup(flags, &args.check)?;
    // A bad --out fails now, not after the whole computation.
    crate::common::check_out(&args.out, robocal_io::OutputKind::Directory, &setup.inputs)?;
    let checked = super::cellargs::Checked::from_setup(setup, &args.check)?;
    let units = args.check.units()?;
    let report = &checked.report;
    let path_name = checked
        .setup
        .path_file
        .as_ref()
        .map_or(String::new(), |p| p.display().to_string());
    let human = HumanReport {
        title: format!("regenerate {path_name}"),
        command: "regenerate",
        tool: None,
        robot: &checked.setup.robot,
        regen: &checked.search.search.chosen,
        cad: None,
        registration: None,
        notes: crate::human::tool_axis_notes(report),
        bounds: Vec::new(),
        waypoint_labels: None,
    };
    write_outputs(&args.out, report, units, &human)?;
    if !args.check.quiet {
        out!("{}", checked.summary())?;
        outln!("  outputs written to {}", args.out.display())?;
    }
    Ok(exit_code(report))
}
