//! `robocal tune`: choose W0 and mu0 for a robot (and optionally a path).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Result, bail};
use robocal_pathregen::{TuneConfig, tune};

use super::check::{CheckOptions, read_path, robot_with_tool};

/// Arguments of `robocal tune`.
///
/// W0 is a quantile of the manipulability W over uniformly sampled configurations; mu0 is the
/// smallest damping whose largest joint step on a probe path stays within
/// --max-joint-step-deg. The probe is --path (with --start-joints) or, without it, a linear
/// move through the least manipulable sampled configuration along its lost direction.
#[derive(Debug, clap::Args)]
#[command(mut_arg("robot", |a| a.required(true).help(
    "Robot: built-in name or a .toml / .urdf model file"
)))]
pub(crate) struct Args {
    #[command(flatten)]
    robot: crate::common::RobotArg,
    #[command(flatten)]
    tool: crate::common::ToolArg,
    /// Probe path CSV (needs --start-joints).
    #[arg(long)]
    path: Option<PathBuf>,
    /// Workspace samples for the W distribution.
    #[arg(long, default_value_t = 5000)]
    samples: usize,
    /// Quantile of W taken as W0.
    #[arg(long, default_value_t = 0.05)]
    percentile: f64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    check: CheckOptions,
}

/// Runs `robocal tune`.
pub(crate) fn run(args: Args) -> Result<ExitCode> {
    let robot = robot_with_tool(&args.robot, &args.tool)?;
    let params = args.check.params(None, &robot)?;
    let probe = match &args.path {
        Some(p) => {
            let path = read_path(p, args.check.units()?)?;
            let Some(start) = args.check.start(&robot)? else {
                bail!("--path needs --start-joints (the probe is followed from them)");
            };
            Some((path, start))
        }
        None => None,
    };
    let config = TuneConfig {
        samples: args.samples,
        percentile: args.percentile,
        ..TuneConfig::default()
    };
    let result = tune(
        &robot,
        probe.as_ref().map(|(p, q)| (p, q.as_slice())),
        &params,
        &config,
    )?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&result)?)?;
        return Ok(ExitCode::SUCCESS);
    }
    outln!("{}: W over {} configurations", robot.name(), args.samples)?;
    for (p, w) in &result.w_quantiles {
        outln!("  {:>4.0} % quantile  W = {w:.5}", p * 100.0)?;
    }
    outln!(
        "W0 = {:.5} (the {:.0} % quantile)",
        result.w0,
        args.percentile * 100.0
    )?;
    outln!("probe: {}", result.probe)?;
    outln!("    mu0   max joint step (deg)   max deviation (mm)   feasible")?;
    for r in &result.tradeoff {
        outln!(
            "  {:>7.4}   {:>20.3}   {:>18.3}   {}",
            r.mu0,
            r.max_joint_step_rad.to_degrees(),
            r.max_position_deviation_m * 1e3,
            r.feasible
        )?;
    }
    if result.mu0_meets_joint_step {
        outln!(
            "mu0 = {:.4}: the smallest damping keeping the joint step within {:.2} deg",
            result.mu0,
            args.check.max_joint_step_deg
        )?;
    } else {
        outln!(
            "mu0 = {:.4}: no candidate kept the joint step within {:.2} deg; this one gives the smallest joint step",
            result.mu0,
            args.check.max_joint_step_deg
        )?;
    }
    Ok(ExitCode::SUCCESS)
}
