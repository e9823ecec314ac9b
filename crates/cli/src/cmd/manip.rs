//! `robocal manip`: manipulability measures for a joint vector.

use std::process::ExitCode;

use crate::common::RobotAtJoints;
use anyhow::Result;

/// Arguments of `robocal manip`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    at: RobotAtJoints,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Runs `robocal manip`.
pub(crate) fn run(args: Args) -> Result<ExitCode> {
    let (robot, q) = args.at.load()?;
    let m = robot.manipulability(&q)?;
    if args.json {
        let doc = serde_json::json!({
            "yoshikawa": m.yoshikawa,
            "singular_values": m.singular_values(),
            "sigma_min": m.min_singular_value,
            "condition_number": if m.condition_number.is_finite() { serde_json::json!(m.condition_number) } else { serde_json::Value::Null },
            "translational": m.translational,
            "rotational": m.rotational,
            "chain_links": robot.chain_links(),
        });
        outln!("{}", serde_json::to_string_pretty(&doc)?)?;
    } else {
        outln!("{} manipulability (SI: m, rad)", robot.name())?;
        if let Some(line) = crate::common::chain_line(&robot) {
            outln!("  {line}")?;
        }
        outln!("  Yoshikawa W        {:.6}", m.yoshikawa)?;
        outln!("  translational W_v  {:.6}", m.translational)?;
        outln!("  rotational W_w     {:.6}", m.rotational)?;
        outln!("  smallest sigma     {:.6}", m.min_singular_value)?;
        outln!("  condition number   {:.3}", m.condition_number)?;
        let s: Vec<String> = m
            .singular_values()
            .iter()
            .map(|v| format!("{v:.5}"))
            .collect();
        outln!("  singular values    {}", s.join(", "))?;
    }
    Ok(ExitCode::SUCCESS)
}
