//! `robocal fk`: the TCP pose for a joint vector.

use std::process::ExitCode;

use anyhow::Result;
use robocal_kinematics::pose::xyzrpy_from_pose;

use crate::common::{RobotAtJoints, ToolArg};

/// Arguments of `robocal fk`.
#[derive(Debug, clap::Args)]
#[command(mut_arg("tool", |a| a.help(
    "Tool (flange to TCP) as x,y,z,u,v,w in mm and degrees; without it the flange is reported"
)))]
pub(crate) struct Args {
    #[command(flatten)]
    at: RobotAtJoints,
    #[command(flatten)]
    tool: ToolArg,
    /// Print JSON (SI positions, degrees for RPY) instead of a teach-pendant table.
    #[arg(long)]
    json: bool,
}

/// Runs `robocal fk`.
pub(crate) fn run(args: Args) -> Result<ExitCode> {
    let (mut robot, q) = args.at.load()?;
    if let Some(tool) = args.tool.tool()? {
        robot = robot.with_tool(tool)?;
    }
    let tcp = robot.fk(&q)?;
    let p = xyzrpy_from_pose(&tcp);
    let rpy_deg = [p[3].to_degrees(), p[4].to_degrees(), p[5].to_degrees()];
    let quat = tcp.rotation.quaternion();
    let m = tcp.to_homogeneous();
    if args.json {
        let matrix: Vec<Vec<f64>> = (0..4)
            .map(|r| (0..4).map(|c| m[(r, c)]).collect())
            .collect();
        let doc = serde_json::json!({
            "position_m": [p[0], p[1], p[2]],
            "rpy_deg": rpy_deg,
            "quaternion_wxyz": [quat.w, quat.i, quat.j, quat.k],
            "matrix": matrix,
            "chain_links": robot.chain_links(),
        });
        outln!("{}", serde_json::to_string_pretty(&doc)?)?;
    } else {
        let frame = if args.tool.is_given() {
            "TCP"
        } else {
            "flange"
        };
        outln!("{} {} pose (base frame)", robot.name(), frame)?;
        if let Some(line) = crate::common::chain_line(&robot) {
            outln!("  {line}")?;
        }
        outln!("  X {:>10.3} mm   U {:>9.3} deg", p[0] * 1e3, rpy_deg[0])?;
        outln!("  Y {:>10.3} mm   V {:>9.3} deg", p[1] * 1e3, rpy_deg[1])?;
        outln!("  Z {:>10.3} mm   W {:>9.3} deg", p[2] * 1e3, rpy_deg[2])?;
        outln!(
            "  quaternion (w, x, y, z) {:.6} {:.6} {:.6} {:.6}",
            quat.w,
            quat.i,
            quat.j,
            quat.k
        )?;
    }
    Ok(ExitCode::SUCCESS)
}
