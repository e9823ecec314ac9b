//! The `program show --json` document: a serde structure of the parsed program.
//!
//! Shape: `{"dialect", "files": [names], "motions": [{"file", "line", "move", "target", "via",
//! "frame", "tool"}], "frames": [{"name", "file", "line", "position_m", "quaternion_wxyz"}],
//! "tools": [same], "not_understood": [{"file", "line", "text"}]}`. A target is
//! `{"position_m": [x, y, z], "quaternion_wxyz": [w, x, y, z]}` (the TCP in the motion's frame,
//! metres), `{"joints_rad": [..]}`, or `null` when the program does not state it (`PTP
//! $AXIS_ACT`); `via` is the via point of a circular motion, else `null`. `frame`/`tool` are
//! the names `program show` prints (`null`: robot base frame / no tool set in the program).
//! Quaternions have a non-negative `w`.

use nalgebra::Isometry3;

use crate::model::{PoseDecl, Program, Target};
use crate::rewrite::canonical;

/// A target in the JSON.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum TargetJson {
    /// A TCP pose in the motion's frame.
    Pose {
        /// `[x, y, z]`, m.
        position_m: [f64; 3],
        /// `[w, x, y, z]`.
        quaternion_wxyz: [f64; 4],
    },
    /// Joint values.
    Joints {
        /// rad.
        joints_rad: Vec<f64>,
    },
}

/// One motion in the JSON.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MotionJson {
    /// File name as given.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// `joint`, `linear` or `circular`.
    #[serde(rename = "move")]
    pub kind: &'static str,
    /// The end point, `null` when not stated.
    pub target: Option<TargetJson>,
    /// The via point (circular motions), else `null`.
    pub via: Option<TargetJson>,
    /// Frame name.
    pub frame: Option<String>,
    /// Tool name.
    pub tool: Option<String>,
}

/// A frame or tool declaration in the JSON.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DeclJson {
    /// Name.
    pub name: String,
    /// File name as given.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// `[x, y, z]`, m.
    pub position_m: [f64; 3],
    /// `[w, x, y, z]`.
    pub quaternion_wxyz: [f64; 4],
}

/// A line not understood.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NotUnderstoodJson {
    /// File name as given.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// The line's text.
    pub text: String,
}

/// The whole `program show --json` document.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ProgramJson {
    /// The dialect (serialised as its name).
    pub dialect: crate::dialect::DialectRef,
    /// File names, main file first.
    pub files: Vec<String>,
    /// Motions in program order.
    pub motions: Vec<MotionJson>,
    /// Frame declarations.
    pub frames: Vec<DeclJson>,
    /// Tool declarations.
    pub tools: Vec<DeclJson>,
    /// Lines passed through without being understood.
    pub not_understood: Vec<NotUnderstoodJson>,
}

fn pose_parts(p: &Isometry3<f64>) -> ([f64; 3], [f64; 4]) {
    let t = p.translation.vector;
    let q = canonical(p.rotation);
    ([t.x, t.y, t.z], [q.w, q.i, q.j, q.k])
}

fn target(t: &Target) -> Option<TargetJson> {
    match t {
        Target::Cartesian(c) => {
            let (position_m, quaternion_wxyz) = pose_parts(&c.pose);
            Some(TargetJson::Pose {
                position_m,
                quaternion_wxyz,
            })
        }
        Target::Joints(j) => Some(TargetJson::Joints {
            joints_rad: j.joints.clone(),
        }),
        Target::Unknown(_) => None,
    }
}

impl ProgramJson {
    /// The document for `program`.
    pub fn new(program: &Program) -> ProgramJson {
        let name = |i: usize| {
            program
                .files
                .get(i)
                .map(|f| f.name.clone())
                .unwrap_or_default()
        };
        let decl = |d: &PoseDecl| {
            let (position_m, quaternion_wxyz) = pose_parts(&d.pose);
            DeclJson {
                name: d.name.clone(),
                file: name(d.file),
                line: d.line,
                position_m,
                quaternion_wxyz,
            }
        };
        ProgramJson {
            dialect: program.dialect,
            files: program.files.iter().map(|f| f.name.clone()).collect(),
            motions: program
                .motions
                .iter()
                .map(|m| MotionJson {
                    file: name(m.file),
                    line: m.line,
                    kind: m.kind.as_str(),
                    target: target(&m.target),
                    via: m.via.as_ref().and_then(target),
                    frame: m.frame.as_ref().map(|f| f.name.clone()),
                    tool: m.tool.as_ref().map(|f| f.name.clone()),
                })
                .collect(),
            frames: program.frames.iter().map(decl).collect(),
            tools: program.tools.iter().map(decl).collect(),
            not_understood: program
                .not_understood
                .iter()
                .map(|n| NotUnderstoodJson {
                    file: name(n.file),
                    line: n.line,
                    text: n.text.clone(),
                })
                .collect(),
        }
    }
}
