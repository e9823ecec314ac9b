//! `robocal tcp`: the tool transform (flange to TCP) from robot poses in which the tool tip
//! touches one fixed point, with residuals, leave-one-out, outliers, 95 % bounds and the line
//! to type into each controller's pendant.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Result, anyhow, bail};
use robocal::tcp::{ToolCalibration, calibrate_tool, flange_poses, pose_mm_deg as tool_mm_deg};
use robocal_io::{parse_tcp_poses_csv, read_text};
use robocal_kinematics::{
    nalgebra::{Isometry3, Point3},
    pose::pose_from_xyzrpy,
};
use robocal_registration::{TcpMethod, TcpOptions, TcpRole};

use crate::common::{RobotArg, angle_unit, beyond_reach_warning, parse_list};

/// What `--help` says about the poses file and the result.
pub(crate) const AFTER_HELP: &str = "\
Poses file (CSV, one row per robot pose; blank lines and # comments skipped):
  q1,...,qn        joint readings as the controller shows them (degrees unless --angle-unit
                   rad), mapped through the robot model's controller convention (e.g. FANUC's
                   J2/J3 coupling) and forward kinematics to the flange pose; needs --robot
  x,y,z,u,v,w      or flange poses in the robot base frame as the controller prints them:
                   mm (a column named x_m is in metres) and degrees, R = Rz(w) Ry(v) Rx(u)
  role             optional: point (default), z or x. A point row touches the fixed point;
                   a z row keeps the orientation of the point row above it with the tip moved
                   from the fixed point along the tool's +z (5point, 6point); an x row likewise
                   along the tool's +x (6point)
The method defaults to what the roles call for. The result is the tool (flange to TCP, flange
frame, mm and deg), the fixed point (robot base frame, mm), residuals and leave-one-out per
row, 95 % bounds, and the tool in ABB, KUKA, FANUC and UR notation.
Exit codes: 0 done (warnings, if any, are printed); 2 bad input, or poses that cannot
determine the TCP (the reason says which pose to add).";

/// Arguments of `robocal tcp`.
#[derive(Debug, clap::Args)]
#[command(mut_arg("robot", |a| a.help(
    "Robot: built-in name or a .toml / .urdf model file; needed for joint readings, and with \
     flange poses used to check that they lie within its reach"
)))]
pub(crate) struct Args {
    #[command(flatten)]
    robot: RobotArg,
    /// CSV of poses: q1..qn or x,y,z,u,v,w, optional role (see below).
    #[arg(long)]
    poses: PathBuf,
    /// 4point (position; orientation given), 5point (and the tool's z from a z row) or
    /// 6point (and the whole orientation from a z and an x row). Default: from the roles.
    #[arg(long)]
    method: Option<String>,
    /// Unit of the angles in the poses file (joints and u,v,w): deg or rad.
    #[arg(long, default_value = "deg")]
    angle_unit: String,
    /// The tool's orientation in the flange frame for the 4-point method, u,v,w in degrees
    /// (R = Rz(w) Ry(v) Rx(u)); default 0,0,0 (the flange's).
    #[arg(long, allow_hyphen_values = true)]
    orientation: Option<String>,
    /// Print JSON (mm and degrees, as the field names say) instead of the summary.
    #[arg(long)]
    json: bool,
}

/// The tool in every controller's notation: (controller, what to type).
fn notations(tool: &Isometry3<f64>) -> Result<Vec<(&'static str, String)>> {
    let abb = super::program::notation("abb", tool)?;
    let kuka = super::program::notation("kuka", tool)?;
    let fanuc = super::program::notation("fanuc", tool)?;
    let ur = super::program::notation("ur", tool)?;
    Ok(vec![
        (
            "abb",
            format!("tooldata tframe := {abb}; (keep the tool's measured tload)"),
        ),
        ("kuka", format!("TOOL_DATA[n]={kuka}")),
        ("fanuc", format!("UTOOL[n] direct entry: {fanuc}")),
        ("ur", format!("set_tcp({ur})")),
    ])
}

fn mm3(p: &Point3<f64>) -> [f64; 3] {
    [p.x * 1e3, p.y * 1e3, p.z * 1e3]
}

/// The cell file's `tool` field (mm, deg).
fn cell_tool_line(tool: &[f64; 6]) -> String {
    format!(
        "tool = [{:.3}, {:.3}, {:.3}, {:.4}, {:.4}, {:.4}]",
        tool[0], tool[1], tool[2], tool[3], tool[4], tool[5]
    )
}

/// Runs `robocal tcp`.
pub(crate) fn run(args: Args) -> Result<ExitCode> {
    let angle = angle_unit(&args.angle_unit)?;
    let robot = match args.robot.load()? {
        Some(robot) => Some(robot),
        None => {
            let chain = &args.robot.chain;
            if chain.base_link.is_some() || chain.tip_link.is_some() {
                bail!("--base-link / --tip-link select a URDF chain: give --robot too");
            }
            None
        }
    };
    let source = args.poses.display().to_string();
    let text = read_text(&args.poses)?;
    let file = parse_tcp_poses_csv(&text, angle, &source)?;
    let method = match &args.method {
        Some(m) => m
            .parse::<TcpMethod>()
            .map_err(|e| anyhow!("--method: {e}"))?,
        None => TcpMethod::from_roles(file.rows.iter().map(|r| r.role)),
    };
    let given = match &args.orientation {
        Some(text) => {
            if method != TcpMethod::FourPoint {
                bail!(
                    "--orientation is for the 4-point method; the {method} method measures the \
                     orientation"
                );
            }
            let v = parse_list("--orientation", text)?;
            if v.len() != 3 {
                bail!("--orientation: expected 3 numbers u,v,w, got {}", v.len());
            }
            let a = angle.to_si_factor();
            Some(pose_from_xyzrpy([0.0, 0.0, 0.0, v[0] * a, v[1] * a, v[2] * a]).rotation)
        }
        None => None,
    };
    if let (Some(n), None) = (file.joint_count, &robot) {
        bail!(
            "{source}: the file gives joint readings (q1..q{n}); --robot is needed to turn them \
             into flange poses"
        );
    }
    let flanges = flange_poses(&file, robot.as_ref())?;
    let mut warnings = Vec::new();
    if let Some(robot) = &robot
        && file.joint_count.is_none()
        && let Some(w) = beyond_reach_warning(
            robot,
            flanges.iter().map(|p| Point3::from(p.translation.vector)),
            &source,
        )
    {
        warnings.push(w.replace("waypoint", "pose"));
    }
    let calibration = calibrate_tool(
        &file,
        robot.as_ref(),
        Some(method),
        given,
        &TcpOptions::default(),
    )?;
    if args.json {
        outln!(
            "{}",
            serde_json::to_string_pretty(&json(&calibration, &warnings)?)?
        )?;
    } else {
        out!("{}", summary(&calibration, &warnings)?)?;
    }
    Ok(ExitCode::SUCCESS)
}

fn json(calibration: &ToolCalibration, warnings: &[String]) -> Result<serde_json::Value> {
    let fit = &calibration.fit;
    let tool = tool_mm_deg(&fit.flange_from_tcp);
    let notation: serde_json::Map<String, serde_json::Value> = notations(&fit.flange_from_tcp)?
        .into_iter()
        .map(|(k, v)| (k.to_string(), serde_json::Value::String(v)))
        .collect();
    let mut doc = calibration.json_mm_deg(warnings);
    if let Some(map) = doc.as_object_mut() {
        map.insert("notation".into(), serde_json::Value::Object(notation));
        map.insert("cell_tool".into(), cell_tool_line(&tool).into());
    }
    Ok(doc)
}

fn summary(calibration: &ToolCalibration, warnings: &[String]) -> Result<String> {
    use std::fmt::Write as _;
    let fit = &calibration.fit;
    let mut out = String::new();
    let tool = tool_mm_deg(&fit.flange_from_tcp);
    let n_points = calibration
        .roles
        .iter()
        .filter(|&&r| r == TcpRole::Point)
        .count();
    writeln!(
        out,
        "tool (flange to TCP, flange frame; {} method, {} point rows of {})",
        fit.method, n_points, calibration.source_name
    )?;
    writeln!(
        out,
        "  x {:.3} y {:.3} z {:.3} mm, u {:.4} v {:.4} w {:.4} deg",
        tool[0], tool[1], tool[2], tool[3], tool[4], tool[5]
    )?;
    let orientation = match fit.uncertainty_95_rad {
        Some(r) => format!("orientation +- {:.3} deg", r.to_degrees()),
        None => "orientation given, not measured".to_string(),
    };
    writeln!(
        out,
        "  95 % bound: position +- {:.3} mm, {orientation}",
        fit.uncertainty_95_m * 1e3
    )?;
    let p = mm3(&fit.point_base);
    writeln!(
        out,
        "fixed point (robot base frame): x {:.3} y {:.3} z {:.3} mm (+- {:.3} mm)",
        p[0],
        p[1],
        p[2],
        fit.point_uncertainty_95_m * 1e3
    )?;
    writeln!(
        out,
        "residuals: RMS {:.4} mm, max {:.4} mm, sigma {:.4} mm per coordinate ({} dof); \
         orientation spread {:.1} / {:.1} / {:.1} deg",
        fit.rms_m * 1e3,
        fit.max_m * 1e3,
        fit.sigma_m * 1e3,
        fit.dof,
        fit.orientation_spread_rad[0].to_degrees(),
        fit.orientation_spread_rad[1].to_degrees(),
        fit.orientation_spread_rad[2].to_degrees()
    )?;
    writeln!(out, "  line  role   residual  leave-one-out (mm)")?;
    for (i, (line, role)) in calibration.lines.iter().zip(&calibration.roles).enumerate() {
        let cell = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{:.4}", x * 1e3));
        let flag = if fit.outliers.contains(&i) {
            "  <- likely outlier"
        } else {
            ""
        };
        writeln!(
            out,
            "  {:>4}  {:<5} {:>9} {:>14}{flag}",
            line,
            role.name(),
            cell(fit.residual_norms_m[i]),
            cell(fit.leave_one_out_m[i])
        )?;
    }
    writeln!(out, "type into the pendant:")?;
    for (name, text) in notations(&fit.flange_from_tcp)? {
        writeln!(out, "  {name:<6} {text}")?;
    }
    writeln!(out, "cell file: {}", cell_tool_line(&tool))?;
    for w in warnings.iter().chain(&calibration.warnings) {
        writeln!(out, "warning: {w}")?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cell_line_reads_back_as_the_tool() {
        let tool = pose_from_xyzrpy([0.0123, -0.004, 0.2015, 0.1, -0.2, 0.3]);
        let line = cell_tool_line(&tool_mm_deg(&tool));
        assert_eq!(
            line,
            "tool = [12.300, -4.000, 201.500, 5.7296, -11.4592, 17.1887]"
        );
    }
}
