//! ABB RAPID (`.mod`, `.modx`, `.prg`): modules with `robtarget`, `jointtarget`, `tooldata`
//! and `wobjdata` declarations and `MoveJ`/`MoveL`/`MoveC`/`MoveAbsJ` instructions.
//!
//! What is read, after ABB's *RAPID Instructions, Functions and Data types* reference:
//!
//! - `robtarget` `[[x,y,z],[q1,q2,q3,q4],[cf1,cf4,cf6,cfx],[eax_a,..,eax_f]]`: position in
//!   mm, orientation a unit quaternion with `q1` the scalar part (w, x, y, z), configuration
//!   `confdata`, external axes (`9E9` = not used; never changed). Declared (`CONST`, `PERS`,
//!   `VAR`, with `LOCAL`/`TASK`) or written inline in a motion.
//! - `jointtarget` `[[rax_1..rax_6],[eax_a..eax_f]]`: robot axes in degrees.
//! - `tooldata` `[robhold,[[x,y,z],[q1..q4]],[mass,[cog],[aom],ix,iy,iz]]`: `tframe` is the
//!   tool's `flange_from_tcp`.
//! - `wobjdata` `[robhold,ufprog,ufmec,[[x,y,z],[q]],[[x,y,z],[q]]]`: the user frame `uframe`
//!   (`base_from_user`) and the object frame `oframe` (`user_from_object`); targets are
//!   relative to the object frame, `base_from_tcp = uframe * oframe * target`.
//! - `MoveJ`/`MoveL` `ToPoint, Speed, Zone, Tool [\WObj:=..]`, `MoveC CirPoint, ToPoint, ..`,
//!   `MoveAbsJ ToJointPos, ..`, and their `DO`/`Sync` variants; optional arguments
//!   (`\Conc`, `\ID`, `\T:=`, `\Z:=`, `\NoEOffs`) are skipped. RoboDK's `tool,\WObj:=wobj`
//!   (comma before the switch) is accepted as well.
//!
//! `tool0` and `wobj0` are the controller's built-in identities (flange and robot base):
//! motions with them have no tool / no frame in the model. A tool or work object declared in
//! another module (or a system module) is a named frame without a value.
//!
//! RAPID names are case-insensitive; so are the instruction names here.
//!
//! Control flow: a compact `IF cond instruction;` is read as its instruction; motions in an
//! `IF`/`TEST`/`WHILE` branch, a compact `IF` or an `ERROR`/`UNDO`/`BACKWARD` handler carry
//! the condition they run under ([`Motion::condition`]), which their verdict states. The
//! procedure calls from `main` are followed (at most [`MAX_CALL_DEPTH`] deep; a recursive
//! call is listed and not followed): each motion reached gets its rank in execution order
//! ([`Motion::execution`]), and a work object passed as a routine parameter is resolved per
//! call through the chain of calls. When every call passes the same work object the motion
//! is in that frame; when calls pass different named ones, each call's frame is kept
//! ([`Program::parameter_frames`]): frame mode corrects each call through its own frame, and
//! targets mode, whose one target line cannot be right in each, does not correct it and names
//! each call (as for a call that passes an expression). A target passed as a parameter is
//! the declared target the calls pass when every call passes the same one; calls that pass
//! different targets (or an expression) leave the motion not corrected, each call named.
//!
//! Passed through and listed in `not_understood`: statements that use a target, tool or work
//! object in a way not modelled (`Offs(p10,0,0,50)`, `RelTool`, `p10.trans.z := ..`,
//! `rdkTool.tframe := ..`, program displacement `PDispOn`/`PDispSet`, `EOffsSet`, other
//! motion instructions such as `TriggL` or `SearchL`), arrays of targets, declarations whose
//! values are expressions, and robot-held or coordinated work objects.
//!
//! A correction keeps `confdata` as printed: recomputing `cf1`/`cf4`/`cf6`/`cfx` needs the
//! joint solution of the corrected pose, so such targets are "configuration not re-checked".

mod calls;
mod decl;
mod lex;
mod motion;
mod read;
mod value;

use std::collections::HashMap;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use robocal_kinematics::pose::{AngleUnit, LengthUnit, PoseConvention};

use crate::dialect::Dialect;
use crate::error::{Location, ProgramError, Result};
use crate::model::{
    CallFrame, CartesianTarget, Configuration, FrameRef, FrameSource, JointTarget, Motion,
    MotionForm, MoveKind, NotUnderstood, NumberField, ParameterFrames, PoseDecl, PoseEncoding,
    Program, SourceFile, Span, Target, TargetOffset,
};

use calls::*;
use decl::*;
use lex::*;
use motion::*;
use read::*;
use value::*;

pub use calls::MAX_CALL_DEPTH;
pub use value::MAX_NESTING;
pub(crate) use value::printed_decimals;

/// The ABB RAPID dialect.
#[derive(Debug, Clone, Copy, Default)]
pub struct Rapid;

/// How RAPID prints a pose: mm and a `w, x, y, z` quaternion.
pub const RAPID_ENCODING: PoseEncoding = PoseEncoding {
    convention: PoseConvention::Quaternion,
    length: LengthUnit::Mm,
    angle: AngleUnit::Deg,
};

impl Dialect for Rapid {
    fn notation_label(&self) -> (&'static str, &'static str) {
        ("ABB (wobjdata uframe)", "mm, quaternion q1 = scalar")
    }

    fn name(&self) -> &'static str {
        "rapid"
    }

    fn extensions(&self) -> &'static [&'static str] {
        &["mod", "modx", "prg", "sys"]
    }

    fn detect(&self, text: &[u8]) -> bool {
        let head = &text[..text.len().min(64 * 1024)];
        let lower = head.to_ascii_lowercase();
        let has = |w: &[u8]| lower.windows(w.len()).any(|x| x == w);
        has(b"module") && (has(b"endmodule") || has(b"robtarget") || has(b"movel") || has(b"movej"))
    }

    fn parse(&self, files: Vec<SourceFile>) -> Result<Program> {
        parse_rapid(files)
    }

    fn notation(&self, pose: &Isometry3<f64>) -> String {
        rapid_notation(pose)
    }

    fn aliases(&self) -> &'static [&'static str] {
        &["abb"]
    }

    fn export(
        &self,
        motions: &[crate::path::PathMotion],
        tool: Option<&Isometry3<f64>>,
        source: &str,
    ) -> Result<crate::export::Export> {
        crate::export::to_rapid(motions, tool, source)
    }
}

/// A pose in RAPID's `pose` notation, `[[x,y,z],[q1,q2,q3,q4]]` (mm, quaternion `w` first,
/// `w >= 0`), as typed for a `wobjdata` `uframe` or a `tooldata` `tframe`.
pub fn rapid_notation(pose: &Isometry3<f64>) -> String {
    let t = pose.translation.vector * 1000.0;
    let q = pose.rotation.into_inner();
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    let f = |v: f64, d: usize| crate::rewrite::format_number(v, d as u16);
    format!(
        "[[{},{},{}],[{},{},{},{}]]",
        f(t.x, 3),
        f(t.y, 3),
        f(t.z, 3),
        f(s * q.w, 8),
        f(s * q.i, 8),
        f(s * q.j, 8),
        f(s * q.k, 8)
    )
}

/// One file being read: its bytes, tokens and the index in the program.
struct Ctx<'a> {
    file: &'a SourceFile,
    index: usize,
    tokens: &'a [Token],
}

impl Ctx<'_> {
    fn src(&self) -> &[u8] {
        &self.file.bytes
    }

    fn tok_text(&self, t: &Token) -> &str {
        text(self.src(), t)
    }

    fn range_text(&self, from: usize, to: usize) -> String {
        if from >= to {
            return String::new();
        }
        let a = self.tokens[from].start;
        let b = self.tokens[to - 1].end;
        String::from_utf8_lossy(&self.src()[a..b]).into_owned()
    }

    fn field(&self, n: &NumLit) -> NumberField {
        NumberField {
            span: self.file.span(self.index, n.start, n.end),
            value: n.value,
            decimals: printed_decimals(&self.src()[n.start..n.end]),
        }
    }

    fn error_at(&self, t: &Token, reason: &str) -> ProgramError {
        parse_error(&self.file.name, t.line, t.col, reason)
    }

    fn not_understood(&self, line: usize) -> NotUnderstood {
        NotUnderstood {
            file: self.index,
            line,
            text: String::from_utf8_lossy(self.file.line_bytes(line))
                .trim()
                .to_string(),
        }
    }
}

/// Everything read from the files, before it becomes a [`Program`].
#[derive(Default)]
struct Collected {
    data: HashMap<String, Data>,
    motions: Vec<Motion>,
    frames: Vec<PoseDecl>,
    tools: Vec<PoseDecl>,
    not_understood: Vec<NotUnderstood>,
    /// The parameters of the routine being read (lower case name -> type name).
    params: HashMap<String, String>,
    /// Why the motions read now are displaced at run time (`PDispOn` at line n), if they are.
    displaced: Option<String>,
    /// The condition under which the motions read now run (see [`Motion::condition`]).
    condition: Option<String>,
    /// Motion targets to fill from declarations once every motion is read.
    pending: Vec<PendingTarget>,
    /// The frame per call of the motions whose work object the calls set differently.
    parameter_frames: Vec<ParameterFrames>,
    /// The motions whose end point is a parameter of their routine: motion index -> the
    /// parameter's lower-case name and type (`robtarget`, `jointtarget`).
    target_params: HashMap<usize, (String, String)>,
}
