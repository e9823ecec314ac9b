//! `robocal manip`: manipulability measures for a joint vector.

use std::process::ExitCode;

use anyhow::Result;
use robocal_kinematics::pose::{AngleUnit, LengthUnit};

use crate::common::{angle_unit, joints_to_si, load_robot, parse_list};

/// Arguments of `robocal manip`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Robot: built-in name (indy7, ur5e, puma560, panda) or a .toml / .urdf model file.
    #[arg(long)]
    robot: String,
    /// Joint values q1,...,qn (degrees unless --angle-unit rad).
    #[arg(long, allow_hyphen_values = true)]
    joints: String,
    /// Unit of the joint angles: deg or rad.
    #[arg(long, default_value = "deg")]
    angle_unit: String,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Runs `robocal manip`.
pub fn run(args: Args) -> Result<ExitCode> {
    let robot = load_robot(&args.robot)?;
    let angle = angle_unit(&args.angle_unit)?;
    let length = if angle == AngleUnit::Rad {
        LengthUnit::M
    } else {
        LengthUnit::Mm
    };
    let q = joints_to_si(
        &robot,
        &parse_list("--joints", &args.joints)?,
        angle,
        length,
    )?;
    let m = robot.manipulability(&q)?;
    if args.json {
        let doc = serde_json::json!({
            "yoshikawa": m.yoshikawa,
            "singular_values": m.singular_values(),
            "sigma_min": m.min_singular_value,
            "condition_number": if m.condition_number.is_finite() { serde_json::json!(m.condition_number) } else { serde_json::Value::Null },
            "translational": m.translational,
            "rotational": m.rotational,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        println!("{} manipulability (SI: m, rad)", robot.name());
        println!("  Yoshikawa W        {:.6}", m.yoshikawa);
        println!("  translational W_v  {:.6}", m.translational);
        println!("  rotational W_w     {:.6}", m.rotational);
        println!("  smallest sigma     {:.6}", m.min_singular_value);
        println!("  condition number   {:.3}", m.condition_number);
        let s: Vec<String> = m
            .singular_values()
            .iter()
            .map(|v| format!("{v:.5}"))
            .collect();
        println!("  singular values    {}", s.join(", "));
    }
    Ok(ExitCode::SUCCESS)
}
