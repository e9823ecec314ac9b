//! Which motions a program's path follows, in which order, and how each is named.
//!
//! The path follows the program's execution order where the reader has one (RAPID: the
//! procedure calls from `main`, each motion once, at the first call that reaches it; see
//! [`robocal_programs::in_execution_order`]), else file order. The motions the entry routine
//! never reaches are not in the path, so they are not checked as if they ran between two
//! others; they are stated instead: a note each, [`ProgramPath::not_reached`], `report.json`
//! `program_order` ([`ProgramPath::order_json`]) and, in a calibration, their correction
//! verdict's reason.

use robocal_io::Report;
use robocal_programs::{
    Corrected, NOT_REACHED, Note, PathMotion, Program, Target, in_execution_order,
};

use super::{MotionRef, ProgramPath};

/// The pendant's line number of a Fanuc LS line (`   5:  L P[3] ...`), `None` for any other
/// dialect or line.
fn pendant_line(program: &Program, file: usize, line: usize) -> Option<usize> {
    if program.dialect.name() != "fanuc-ls" {
        return None;
    }
    let text = program.files.get(file)?.line_bytes(line);
    let text = std::str::from_utf8(text).ok()?.trim_start();
    let (number, _) = text.split_once(':')?;
    number.trim().parse().ok()
}

/// The name a target is reported by: a named target's name, or the text of a target the
/// program does not state.
fn target_name(t: &Target) -> Option<String> {
    match t {
        Target::Cartesian(c) => c.name.clone(),
        Target::Joints(j) => j.name.clone(),
        Target::Unknown(text) => Some(text.clone()),
    }
}

/// The [`MotionRef`] of a resolved motion of `program`.
pub(super) fn motion_ref(program: &Program, m: &PathMotion) -> MotionRef {
    let source = &program.motions[m.motion];
    MotionRef {
        motion: m.motion,
        file: m.file.clone(),
        line: m.line,
        pendant_line: pendant_line(program, source.file, source.line),
        target: target_name(&source.target),
        kind: m.kind.as_str(),
        joint_target: matches!(source.target, Target::Joints(_)),
    }
}

/// The motions the path follows.
pub(super) struct Followed {
    /// The motions in the order the path follows them.
    pub(super) motions: Vec<PathMotion>,
    /// The order is the program's execution order, not file order.
    pub(super) execution_order: bool,
    /// The motions the entry routine never reaches (not in `motions`).
    pub(super) not_reached: Vec<MotionRef>,
}

/// The motions of `motions` (file order, from `base_path`) in the order the path follows
/// them; a note in `notes` for each motion left out because the entry routine never
/// reaches it.
pub(super) fn followed(
    program: &Program,
    motions: Vec<PathMotion>,
    notes: &mut Vec<Note>,
) -> Followed {
    let execution_order = program.motions.iter().any(|m| m.execution.is_some());
    let (motions, left_out) = in_execution_order(program, motions);
    notes.extend(left_out.iter().map(|m| Note {
        file: m.file.clone(),
        line: m.line,
        message: NOT_REACHED.to_string(),
    }));
    Followed {
        motions,
        execution_order,
        not_reached: left_out.iter().map(|m| motion_ref(program, m)).collect(),
    }
}

/// Why a path has no waypoint: no motion to a stated target, or none that the entry routine
/// reaches.
pub(super) fn no_motion_reason(not_reached: &[MotionRef]) -> String {
    if not_reached.is_empty() {
        "the program has no motion to a stated target".to_string()
    } else {
        format!(
            "no motion to a stated target is reached from the program's entry routine (main); \
             {} motion(s) are in routines it never calls",
            not_reached.len()
        )
    }
}

impl ProgramPath {
    /// How the path is ordered, as `report.json` `program_order` states it: `order`
    /// (`execution` or `file`), `followed` (what that means for a routine called more than
    /// once) and `not_reached` (the motions left out, not checked: file, line, target).
    pub fn order_json(&self) -> serde_json::Value {
        let (order, followed) = if self.execution_order {
            (
                "execution",
                "the procedure calls from the entry routine (main), each motion once, where \
                 the first call reaches it: a routine called more than once is checked at its \
                 first call only",
            )
        } else {
            ("file", "the motions in file order")
        };
        serde_json::json!({
            "order": order,
            "followed": followed,
            "not_reached": self.not_reached,
            "not_reached_reason": NOT_REACHED,
        })
    }
}

/// Where the path follows execution order, `report.json` says so (`program_order`, see
/// [`ProgramPath::order_json`]); a file-order path adds nothing.
pub(super) fn state_order(report: &mut Report, path: &ProgramPath) {
    if path.execution_order {
        report
            .extra
            .insert("program_order".into(), path.order_json());
    }
}

/// A calibration's correction and report with the path's order stated: the report's
/// `program_order` ([`state_order`]), and the motions the program's entry routine never
/// reaches, which are not in the checked path: their correction verdict says so (and the
/// correction's notes, which the front ends print), so a corrected target that no check has
/// seen is never taken for a checked one.
pub(super) fn stated(
    mut corrected: Corrected,
    report: &mut Report,
    path: &ProgramPath,
) -> Corrected {
    state_order(report, path);
    for r in &path.not_reached {
        if let Some(v) = corrected.motions.iter_mut().find(|v| v.motion == r.motion) {
            let what = "not reached from main: not checked";
            v.reason = if v.reason.is_empty() {
                what.to_string()
            } else {
                format!("{}; {what}", v.reason)
            };
        }
        corrected.notes.push(Note {
            file: r.file.clone(),
            line: r.line,
            message: NOT_REACHED.to_string(),
        });
    }
    corrected
}
