//! Fanuc LS, the ASCII form of a teach-pendant (TP) program (`.ls`).
//!
//! An LS file has sections: `/PROG name`, `/ATTR` (owner, dates, line count, default group),
//! `/APPL`, `/MN` (the numbered program lines) and `/POS` (the taught positions), then
//! `/END`. What is read, after Fanuc's *HandlingTool Operator's Manual* and the LS files that
//! controllers and offline tools (RoboDK, ROBOGUIDE) write:
//!
//! - `/MN` motion lines `n:J P[1] 100% FINE ;`, `n:L P[2:name] 500mm/sec CNT50 ;`, and the
//!   circular motion `n:C P[3]` with its continuation line `: P[4] 200mm/sec FINE ;` (via
//!   point first). `UFRAME_NUM=n` and `UTOOL_NUM=n` select the frame and tool.
//! - `/POS` entries `P[n]{ GP1: UF : 1, UT : 2, CONFIG : 'N U T, 0, 0, 0', X = .. mm,
//!   Y = .. mm, Z = .. mm, W = .. deg, P = .. deg, R = .. deg };`, where W, P, R are rotations
//!   about the fixed X, Y and Z axes, `R = Rz(R) Ry(P) Rx(W)`; or the joint representation
//!   `J1 = .. deg, .., J6 = .. deg`. Only motion group 1 (`GP1`) is modelled; other groups'
//!   numbers are kept as they are.
//!
//! Frames and tools: a position is stored relative to the user frame `UF n` and tool `UT n`
//! it was taught with. **The LS file does not contain the frame or tool values**: they live
//! in the controller's frame tables (`$MNUFRAME`, `$MNUTOOL`, set on the pendant). They are
//! therefore named frames without a value, `UF1`, `UF2`, .. and tools `UT1`, ..: give a user
//! frame's value with `--frame UF1=frame.json` to correct targets in it, and type a corrected
//! frame on the pendant. `UF 0` is the world frame, taken here as the robot base frame in
//! which the correction is expressed (a motion in `UF 0` has no frame in the model).
//!
//! Passed through and listed in `not_understood`: motions to position registers (`PR[n]`,
//! held by the controller), motions with `Offset`, `Tool_Offset`, `VOFFSET` or an `INC` that
//! turns the tool or moves the joints, `A` (circular arc) motions, `UFRAME[n]=`/
//! `UTOOL[n]=` assignments, other instructions that use positions (`PR[1]=P[3]`), and
//! positions with more than one motion group.
//!
//! `INC` with a Cartesian position whose `W`, `P`, `R` are 0 is an increment along the user
//! frame's axes ([`crate::model::Increment`]): a correction turns it by its rotation seen in
//! the frame (see [`mod@crate::correct`]).
//!
//! A position with components printed as `*` (not taught) has no value: motions to it are
//! listed and not corrected, with the untaught components named; the file is still read.
//!
//! A correction keeps the `CONFIG` string as printed: whether the corrected pose keeps
//! flip/up/top and the turn numbers needs the joint solution, so such targets are reported as
//! "configuration not re-checked".

mod mn;
mod pos;

use std::collections::HashMap;

use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use robocal_kinematics::pose::{
    AngleUnit, LengthUnit, PoseConvention, matrix_from_rpy, xyzrpy_from_pose,
};

use crate::dialect::{Dialect, DialectRef};
use crate::error::{Location, ProgramError, Result};
use crate::model::{
    CartesianTarget, Configuration, FrameRef, Increment, IncrementFrame, JointTarget, Motion,
    MotionForm, MoveKind, NotUnderstood, NumberField, PoseEncoding, Program, SourceFile, Target,
};
use crate::rapid::printed_decimals;
use mn::*;
use pos::*;

/// The Fanuc LS dialect.
#[derive(Debug, Clone, Copy, Default)]
pub struct FanucLs;

/// How an LS position is printed: `X, Y, Z` in mm, `W, P, R` in degrees,
/// `R = Rz(R) Ry(P) Rx(W)` (the roll-pitch-yaw convention of `robocal_kinematics::pose`).
pub const FANUC_ENCODING: PoseEncoding = PoseEncoding {
    convention: PoseConvention::Rpy,
    length: LengthUnit::Mm,
    angle: AngleUnit::Deg,
};

impl Dialect for FanucLs {
    fn notation_label(&self) -> (&'static str, &'static str) {
        (
            "Fanuc (user frame)",
            "mm, deg (W about X, P about Y, R about Z)",
        )
    }

    fn name(&self) -> &'static str {
        "fanuc-ls"
    }

    fn extensions(&self) -> &'static [&'static str] {
        &["ls"]
    }

    fn detect(&self, text: &[u8]) -> bool {
        let head = &text[..text.len().min(64 * 1024)];
        let starts = head
            .iter()
            .position(|c| !c.is_ascii_whitespace())
            .is_some_and(|i| head[i..].starts_with(b"/PROG"));
        starts && head.windows(4).any(|w| w == b"/MN\n" || w == b"/MN\r")
    }

    fn parse(&self, files: Vec<SourceFile>) -> Result<Program> {
        parse_fanuc(files)
    }

    fn notation(&self, pose: &Isometry3<f64>) -> String {
        fanuc_notation(pose)
    }

    fn aliases(&self) -> &'static [&'static str] {
        &["fanuc", "ls"]
    }

    fn export(
        &self,
        motions: &[crate::path::PathMotion],
        tool: Option<&Isometry3<f64>>,
        source: &str,
    ) -> Result<crate::export::Export> {
        crate::export::to_fanuc_ls(motions, tool, source)
    }
}

/// A frame in the pendant's user-frame notation: `X = .. mm, Y = .. mm, Z = .. mm,
/// W = .. deg, P = .. deg, R = .. deg` (`R = Rz(R) Ry(P) Rx(W)`).
pub fn fanuc_notation(pose: &Isometry3<f64>) -> String {
    let v = xyzrpy_from_pose(pose);
    let f = |x: f64, d: u16| crate::rewrite::format_number(x, d);
    format!(
        "X = {} mm, Y = {} mm, Z = {} mm, W = {} deg, P = {} deg, R = {} deg",
        f(v[0] * 1000.0, 3),
        f(v[1] * 1000.0, 3),
        f(v[2] * 1000.0, 3),
        f(v[3].to_degrees(), 5),
        f(v[4].to_degrees(), 5),
        f(v[5].to_degrees(), 5)
    )
}

fn syntax(file: &SourceFile, byte: usize, reason: impl Into<String>) -> ProgramError {
    ProgramError::Syntax {
        at: file.location(byte.min(file.bytes.len())),
        reason: reason.into(),
    }
}

fn parse_error(file: &str, line: usize, col: usize, reason: &str) -> ProgramError {
    ProgramError::Syntax {
        at: Location {
            file: file.to_string(),
            line,
            column: col,
        },
        reason: reason.to_string(),
    }
}

fn parse_fanuc(files: Vec<SourceFile>) -> Result<Program> {
    let mut motions = Vec::new();
    let mut not_understood = Vec::new();
    for (index, file) in files.iter().enumerate() {
        read_file(file, index, &mut motions, &mut not_understood)?;
    }
    let mut program = Program::new(DialectRef::new(&FanucLs), files);
    program.motions = motions;
    program.not_understood = not_understood;
    Ok(program)
}
