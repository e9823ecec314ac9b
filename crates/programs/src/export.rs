//! Neutral export of a program's motions into another controller's language.
//!
//! The export carries the motions (joint / linear / circular with its via point), their targets
//! (Cartesian TCP poses in the robot base frame, or joint values) and the tool; every frame is
//! resolved into the robot base frame first ([`crate::path::base_path`]), so the exported
//! program needs no frame on the controller. Not carried over, and said so in a comment at the
//! top of the file and in [`Export::not_carried_over`]: speeds, zones / blending,
//! accelerations, configuration data, I/O and all program logic. Numbers are printed with
//! 9 decimals (1e-9 m in metres, 1e-6 mm in millimetres, 1e-9 deg), so that parsing the export
//! gives the same motions to well below 1e-6 m / 1e-6 rad.
//!
//! One function per target: [`to_urscript`], [`to_krl`], [`to_rapid`], [`to_fanuc_ls`].

use std::fmt::Write as _;

use nalgebra::Isometry3;
use robocal_kinematics::pose::{PoseConvention, vector_from_pose};

use crate::error::{ProgramError, Result};
use crate::model::MoveKind;
use crate::path::PathMotion;

/// Most joints a joint target of an export may have (the robot arm axes of all four dialects).
pub const MAX_EXPORT_JOINTS: usize = 6;

/// What is never carried over by an export.
pub const NOT_CARRIED_OVER: &str = "speeds, zones/blending, accelerations, configuration data, \
                                    I/O and program logic";

/// An exported program.
#[derive(Debug, Clone, PartialEq)]
pub struct Export {
    /// The program text.
    pub text: String,
    /// What was not carried over (also written as a comment at the top of `text`).
    pub not_carried_over: String,
}

/// The export of `motions` and `tool` into the language of `target`:
/// [`crate::Dialect::export`].
///
/// # Errors
/// The exporter's errors ([`ProgramError::InvalidInput`] naming `--to` for a dialect without
/// an exporter).
pub fn export(
    target: crate::DialectRef,
    motions: &[PathMotion],
    tool: Option<&Isometry3<f64>>,
    source: &str,
) -> Result<Export> {
    target.export(motions, tool, source)
}

/// The comment lines at the top of every export (`comment` is the language's comment mark).
pub fn header(comment: &str, source: &str) -> String {
    format!(
        "{comment} neutral export by robocal of {source}: motions, targets and tool only; \
         every target in the robot base frame\n{comment} not carried over: {NOT_CARRIED_OVER}\n"
    )
}

/// The finished export of `text`.
///
/// # Errors
/// None; a `Result` for the exporters' convenience.
pub fn finished(text: String) -> Result<Export> {
    Ok(Export {
        text,
        not_carried_over: NOT_CARRIED_OVER.to_string(),
    })
}

/// An error naming the motion's `file:line`.
pub fn bad_motion(m: &PathMotion, reason: &str) -> ProgramError {
    ProgramError::InvalidInput {
        field: format!("{}:{}", m.file, m.line),
        reason: reason.into(),
    }
}

/// The joint values of `m` when it is a joint target (at most [`MAX_EXPORT_JOINTS`]).
///
/// # Errors
/// More joints than [`MAX_EXPORT_JOINTS`].
pub fn joints_of(m: &PathMotion) -> Result<Option<&[f64]>> {
    match &m.joints {
        Some(j) if j.len() > MAX_EXPORT_JOINTS => Err(bad_motion(
            m,
            &format!("a joint target with {} joints cannot be exported", j.len()),
        )),
        Some(j) => Ok(Some(j.as_slice())),
        None => Ok(None),
    }
}

/// The pose of `m`.
///
/// # Errors
/// A joint target without a robot (no pose).
pub fn pose_of(m: &PathMotion) -> Result<&Isometry3<f64>> {
    m.pose
        .as_ref()
        .ok_or_else(|| bad_motion(m, "the target has no pose (a joint target without a robot)"))
}

/// The via point of a circular `m`.
///
/// # Errors
/// A circular motion without its via point.
pub fn via_of(m: &PathMotion) -> Result<&Isometry3<f64>> {
    m.via
        .as_ref()
        .ok_or_else(|| bad_motion(m, "a circular motion without its via point"))
}

fn list(v: &[f64], scale: f64, sep: &str) -> String {
    v.iter()
        .map(|x| format!("{:.9}", x * scale))
        .collect::<Vec<_>>()
        .join(sep)
}

/// URScript: `movej`/`movel`/`movec` with `p[x, y, z, rx, ry, rz]` (m, rotation vector) or
/// joint lists (rad), the tool as `set_tcp`.
///
/// # Errors
/// A motion without the data its kind needs.
pub fn to_urscript(
    motions: &[PathMotion],
    tool: Option<&Isometry3<f64>>,
    source: &str,
) -> Result<Export> {
    let p = |pose: &Isometry3<f64>| {
        format!(
            "p[{}]",
            list(
                &vector_from_pose(PoseConvention::RotationVector, pose),
                1.0,
                ", "
            )
        )
    };
    let mut out = header("#", source);
    out.push_str("def robocal_export():\n");
    if let Some(t) = tool {
        let _ = writeln!(out, "  set_tcp({})", p(t));
    }
    for m in motions {
        let line = match (m.kind, joints_of(m)?) {
            (MoveKind::Circular, _) => format!("movec({}, {})", p(via_of(m)?), p(pose_of(m)?)),
            (MoveKind::Joint, Some(j)) => format!("movej([{}])", list(j, 1.0, ", ")),
            (MoveKind::Linear, Some(j)) => format!("movel([{}])", list(j, 1.0, ", ")),
            (MoveKind::Joint, None) => format!("movej({})", p(pose_of(m)?)),
            (MoveKind::Linear, None) => format!("movel({})", p(pose_of(m)?)),
        };
        let _ = writeln!(out, "  {line}");
    }
    out.push_str("end\n");
    finished(out)
}

/// KUKA KRL (a `.src` with inline targets): `PTP/LIN {X, Y, Z, A, B, C}` (mm, deg),
/// `PTP {AXIS: A1 ..}` (deg), `CIRC via, end`, the tool as `$TOOL`.
///
/// # Errors
/// A motion without the data its kind needs; a linear motion to a joint target.
pub fn to_krl(
    motions: &[PathMotion],
    tool: Option<&Isometry3<f64>>,
    source: &str,
) -> Result<Export> {
    let frame = |pose: &Isometry3<f64>| {
        let v = vector_from_pose(PoseConvention::KukaAbc, pose);
        format!(
            "{{X {:.9}, Y {:.9}, Z {:.9}, A {:.9}, B {:.9}, C {:.9}}}",
            v[0] * 1e3,
            v[1] * 1e3,
            v[2] * 1e3,
            v[3].to_degrees(),
            v[4].to_degrees(),
            v[5].to_degrees()
        )
    };
    let mut out = header(";", source);
    out.push_str("DEF robocal_export( )\n");
    if let Some(t) = tool {
        let _ = writeln!(out, "$TOOL = {}", frame(t));
    }
    for m in motions {
        let line = match (m.kind, joints_of(m)?) {
            (MoveKind::Circular, _) => {
                format!("CIRC {}, {}", frame(via_of(m)?), frame(pose_of(m)?))
            }
            (MoveKind::Joint, Some(j)) => {
                let axes: Vec<String> = j
                    .iter()
                    .enumerate()
                    .map(|(i, q)| format!("A{} {:.9}", i + 1, q.to_degrees()))
                    .collect();
                format!("PTP {{AXIS: {}}}", axes.join(", "))
            }
            (MoveKind::Linear, Some(_)) => {
                return Err(bad_motion(m, "KRL has no linear motion to a joint target"));
            }
            (MoveKind::Joint, None) => format!("PTP {}", frame(pose_of(m)?)),
            (MoveKind::Linear, None) => format!("LIN {}", frame(pose_of(m)?)),
        };
        let _ = writeln!(out, "{line}");
    }
    out.push_str("END\n");
    finished(out)
}

/// ABB RAPID: `MoveJ/MoveL/MoveC` with inline robtargets (mm, quaternion w first, configuration
/// `[0,0,0,0]`), `MoveAbsJ` with inline jointtargets (deg), the tool as a `tooldata`.
///
/// # Errors
/// A motion without the data its kind needs; a linear motion to a joint target.
pub fn to_rapid(
    motions: &[PathMotion],
    tool: Option<&Isometry3<f64>>,
    source: &str,
) -> Result<Export> {
    let pose = |p: &Isometry3<f64>| {
        let v = vector_from_pose(PoseConvention::Quaternion, p);
        format!(
            "[{}],[{}]",
            list(&v[..3], 1e3, ","),
            list(&v[3..], 1.0, ",")
        )
    };
    let robtarget =
        |p: &Isometry3<f64>| format!("[{},[0,0,0,0],[9E9,9E9,9E9,9E9,9E9,9E9]]", pose(p));
    let mut out = header("!", source);
    out.push_str("MODULE robocal_export\n");
    let tool_name = match tool {
        Some(t) => {
            let _ = writeln!(
                out,
                "PERS tooldata robocal_tool := [TRUE,[{}],[1,[0,0,1],[1,0,0,0],0,0,0]];",
                pose(t)
            );
            "robocal_tool"
        }
        None => "tool0",
    };
    out.push_str("PROC main()\n");
    for m in motions {
        let line = match (m.kind, joints_of(m)?) {
            (MoveKind::Circular, _) => format!(
                "MoveC {},{},v100,fine,{tool_name};",
                robtarget(via_of(m)?),
                robtarget(pose_of(m)?)
            ),
            (MoveKind::Joint, Some(j)) => {
                let mut axes: Vec<String> =
                    j.iter().map(|q| format!("{:.9}", q.to_degrees())).collect();
                axes.resize(MAX_EXPORT_JOINTS, "9E9".to_string());
                format!(
                    "MoveAbsJ [[{}],[9E9,9E9,9E9,9E9,9E9,9E9]],v100,fine,{tool_name};",
                    axes.join(",")
                )
            }
            (MoveKind::Linear, Some(_)) => {
                return Err(bad_motion(
                    m,
                    "RAPID has no linear motion to a joint target",
                ));
            }
            (MoveKind::Joint, None) => {
                format!("MoveJ {},v100,fine,{tool_name};", robtarget(pose_of(m)?))
            }
            (MoveKind::Linear, None) => {
                format!("MoveL {},v100,fine,{tool_name};", robtarget(pose_of(m)?))
            }
        };
        let _ = writeln!(out, "    {line}");
    }
    out.push_str("ENDPROC\nENDMODULE\n");
    finished(out)
}

/// Appends position `P[n]` (`n` the next number, returned) to the `/POS` section: joint
/// values `j` (deg) where given, else the pose `p` in the base frame (mm, deg).
fn fanuc_point(
    pos: &mut String,
    n: &mut usize,
    p: Option<&Isometry3<f64>>,
    j: Option<&[f64]>,
) -> usize {
    *n += 1;
    let n = *n;
    let _ = write!(pos, "P[{n}]{{\n   GP1:\n\tUF : 0, UT : 1,");
    match (j, p) {
        (Some(j), _) => {
            pos.push('\n');
            let parts: Vec<String> = j
                .iter()
                .enumerate()
                .map(|(i, q)| format!("J{}= {:.9} deg", i + 1, q.to_degrees()))
                .collect();
            let _ = writeln!(pos, "\t{}", parts.join(",\t"));
        }
        (None, Some(p)) => {
            let v = vector_from_pose(PoseConvention::Rpy, p);
            let _ = writeln!(pos, "\t\tCONFIG : 'N U T, 0, 0, 0',");
            let _ = writeln!(
                pos,
                "\tX = {:.9}  mm,\tY = {:.9}  mm,\tZ = {:.9}  mm,\n\tW = {:.9} deg,\tP = {:.9} deg,\tR = {:.9} deg",
                v[0] * 1e3,
                v[1] * 1e3,
                v[2] * 1e3,
                v[3].to_degrees(),
                v[4].to_degrees(),
                v[5].to_degrees()
            );
        }
        (None, None) => {}
    }
    pos.push_str("};\n");
    n
}

/// Fanuc LS (ASCII TP): `J/L/C P[n]` lines in `/MN`, the positions in `/POS` with `UF : 0`
/// (the robot base frame), `X, Y, Z` (mm) `W, P, R` (deg, `R = Rz(R) Ry(P) Rx(W)`) or
/// `J1..Jn` (deg). A Fanuc program cannot declare a tool: the positions use `UT : 1`, and the
/// tool's pose is written as a comment (set UTOOL 1 to it on the controller).
///
/// # Errors
/// A motion without the data its kind needs.
pub fn to_fanuc_ls(
    motions: &[PathMotion],
    tool: Option<&Isometry3<f64>>,
    source: &str,
) -> Result<Export> {
    let mut mn: Vec<String> = Vec::new();
    let mut pos = String::new();
    let mut n = 0usize;
    let mut point = |pos: &mut String, p: Option<&Isometry3<f64>>, j: Option<&[f64]>| -> usize {
        fanuc_point(pos, &mut n, p, j)
    };
    for m in motions {
        let j = joints_of(m)?;
        let p = if j.is_some() { None } else { Some(pose_of(m)?) };
        match m.kind {
            MoveKind::Circular => {
                let v = point(&mut pos, Some(via_of(m)?), None);
                let e = point(&mut pos, Some(pose_of(m)?), None);
                mn.push(format!("C P[{v}]\n    :  P[{e}] 100mm/sec FINE    ;"));
            }
            MoveKind::Joint => {
                let k = point(&mut pos, p, j);
                mn.push(format!("J P[{k}] 100% FINE    ;"));
            }
            MoveKind::Linear => {
                let k = point(&mut pos, p, j);
                mn.push(format!("L P[{k}] 100mm/sec FINE    ;"));
            }
        }
    }
    let mut out = String::from("/PROG  ROBOCAL_EXPORT\n/ATTR\n");
    let _ = writeln!(
        out,
        "COMMENT\t\t= \"robocal neutral export of {}\";",
        source.replace('"', "'")
    );
    out.push_str("DEFAULT_GROUP\t= 1,*,*,*,*;\n/MN\n");
    let mut lines = vec![format!(" ! not carried over: {NOT_CARRIED_OVER} ;")];
    if let Some(t) = tool {
        let v = vector_from_pose(PoseConvention::Rpy, t);
        lines.push(format!(
            " ! set UTOOL 1 to X {:.6} Y {:.6} Z {:.6} mm W {:.6} P {:.6} R {:.6} deg ;",
            v[0] * 1e3,
            v[1] * 1e3,
            v[2] * 1e3,
            v[3].to_degrees(),
            v[4].to_degrees(),
            v[5].to_degrees()
        ));
    }
    lines.extend(mn);
    for (i, l) in lines.iter().enumerate() {
        let _ = writeln!(out, "{:>4}:{l}", i + 1);
    }
    out.push_str("/POS\n");
    out.push_str(&pos);
    out.push_str("/END\n");
    finished(out)
}
