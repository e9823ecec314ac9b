//! `robocal fk`: the TCP pose for a joint vector.

use std::process::ExitCode;

use anyhow::Result;
use robocal_kinematics::pose::{AngleUnit, LengthUnit, xyzrpy_from_pose};

use crate::common::{angle_unit, joints_to_si, length_unit, load_robot, parse_list, parse_pose};

/// Arguments of `robocal fk`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Robot: built-in name (indy7, ur5e, puma560, panda) or a .toml / .urdf model file.
    #[arg(long)]
    robot: String,
    /// Joint values q1,...,qn (degrees unless --angle-unit rad; prismatic joints in mm).
    #[arg(long, allow_hyphen_values = true)]
    joints: String,
    /// Unit of the joint angles: deg or rad.
    #[arg(long, default_value = "deg")]
    angle_unit: String,
    /// Tool (flange to TCP) as x,y,z,u,v,w in mm and degrees; without it the flange is reported.
    #[arg(long, allow_hyphen_values = true)]
    tool: Option<String>,
    /// Print JSON (SI positions, degrees for RPY) instead of a teach-pendant table.
    #[arg(long)]
    json: bool,
}

/// Runs `robocal fk`.
pub fn run(args: Args) -> Result<ExitCode> {
    let mut robot = load_robot(&args.robot)?;
    if let Some(tool) = &args.tool {
        robot = robot.with_tool(parse_pose("--tool", tool, LengthUnit::Mm, AngleUnit::Deg)?)?;
    }
    let angle = angle_unit(&args.angle_unit)?;
    let length = if angle == AngleUnit::Rad {
        length_unit("m")?
    } else {
        LengthUnit::Mm
    };
    let q = joints_to_si(
        &robot,
        &parse_list("--joints", &args.joints)?,
        angle,
        length,
    )?;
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
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        let frame = if args.tool.is_some() { "TCP" } else { "flange" };
        println!("{} {} pose (base frame)", robot.name(), frame);
        println!("  X {:>10.3} mm   U {:>9.3} deg", p[0] * 1e3, rpy_deg[0]);
        println!("  Y {:>10.3} mm   V {:>9.3} deg", p[1] * 1e3, rpy_deg[1]);
        println!("  Z {:>10.3} mm   W {:>9.3} deg", p[2] * 1e3, rpy_deg[2]);
        println!(
            "  quaternion (w, x, y, z) {:.6} {:.6} {:.6} {:.6}",
            quat.w, quat.i, quat.j, quat.k
        );
    }
    Ok(ExitCode::SUCCESS)
}
