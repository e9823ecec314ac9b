//! The correction's scope: the registered work object's frame, and which motions are in
//! scope (its motions, and the joint targets between them) and why each other one is not.

use super::{CorrectionOptions, Scope, frame_label};
use crate::error::{ProgramError, Result};
use crate::model::{CallFrame, FrameRef, FrameSource, Motion, MoveKind, Program, Target};

/// The motion has a Cartesian end point or via point.
pub(super) fn is_cartesian(m: &Motion) -> bool {
    matches!(m.target, Target::Cartesian(_)) || matches!(m.via, Some(Target::Cartesian(_)))
}

/// A joint target, or a joint motion to a target the program does not state, in no frame
/// and not flagged (a home held by the controller).
pub(super) fn is_joint_like(m: &Motion) -> bool {
    matches!(m.target, Target::Joints(_))
        || (matches!(m.target, Target::Unknown(_))
            && m.kind == MoveKind::Joint
            && m.frame.is_none()
            && m.issues.is_empty())
}

/// The work object the scope is taken from: `Some(None)` for the robot base frame, `None`
/// for [`Scope::All`].
pub(super) fn work_object(
    program: &Program,
    options: &CorrectionOptions,
) -> Result<Option<Option<String>>> {
    if options.scope == Scope::All {
        return Ok(None);
    }
    let mut used: Vec<Option<String>> = Vec::new();
    let mut use_frame = |f: &Option<FrameRef>| {
        let f = f.as_ref().map(|f| f.name.clone());
        if !used.contains(&f) {
            used.push(f);
        }
    };
    for (i, m) in program.motions.iter().enumerate() {
        if is_joint_like(m) {
            continue;
        }
        if m.frame_source == FrameSource::Parameter {
            // The frames the calls pass, where each call names one.
            for c in program.parameter_frames_of(i).map_or(&[][..], |p| &p.calls) {
                use_frame(&c.frame);
            }
            continue;
        }
        use_frame(&m.frame);
    }
    let list = || {
        used.iter()
            .map(|f| f.clone().unwrap_or_else(|| "base".into()))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if let Some(want) = &options.work_object {
        let want = want.trim();
        if want.eq_ignore_ascii_case("base") && used.contains(&None) {
            return Ok(Some(None));
        }
        return match used.iter().flatten().find(|f| f.eq_ignore_ascii_case(want)) {
            Some(f) => Ok(Some(Some(f.clone()))),
            None => Err(ProgramError::InvalidInput {
                field: "work object".into(),
                reason: format!(
                    "no Cartesian motion of the program is in frame '{want}' (the motions use: {})",
                    if used.is_empty() {
                        "none".to_string()
                    } else {
                        list()
                    }
                ),
            }),
        };
    }
    let named: Vec<&String> = used.iter().flatten().collect();
    match named.len() {
        0 => Ok(Some(None)),
        1 => Ok(Some(Some(named[0].clone()))),
        _ => Err(ProgramError::InvalidInput {
            field: "work object".into(),
            reason: format!(
                "the program's motions use several frames ({}); name the registered work \
                 object (--work-object NAME) or move every motion (--scope all)",
                list()
            ),
        }),
    }
}

/// Which motions are in scope, and why each other one is not.
pub(super) fn in_scope(
    program: &Program,
    wo: &Option<Option<String>>,
) -> Vec<std::result::Result<(), String>> {
    let Some(wo) = wo else {
        return vec![Ok(()); program.motions.len()];
    };
    let matches = |m: &Motion| in_frame(&m.frame, wo);
    // A motion whose frame each call sets: whether some call passes the work object.
    let some_call = |i: usize| {
        program
            .parameter_frames_of(i)
            .map(|p| p.calls.iter().any(|c| in_frame(&c.frame, wo)))
    };
    let inside: Vec<usize> = program
        .motions
        .iter()
        .enumerate()
        .filter(|(i, m)| is_cartesian(m) && (matches(m) || some_call(*i) == Some(true)))
        .map(|(i, _)| i)
        .collect();
    // Where a motion comes in the program's run: its rank in execution order when the reader
    // followed the calls for every motion, else its place in the file.
    let by_run = program.motions.iter().all(|m| m.execution.is_some());
    let place = |i: usize| -> usize {
        if by_run {
            program.motions[i].execution.unwrap_or(i)
        } else {
            i
        }
    };
    let inside: Vec<usize> = inside.into_iter().map(place).collect();
    let (first, last) = (inside.iter().min().copied(), inside.iter().max().copied());
    let wo_name = wo.clone().unwrap_or_else(|| "base".into());
    program
        .motions
        .iter()
        .enumerate()
        .map(|(i, m)| {
            if m.frame_source == FrameSource::Parameter {
                match some_call(i) {
                    Some(false) => Err(format!(
                        "other frame in every call ({}; work object {wo_name})",
                        program.call_sites(
                            program.parameter_frames_of(i).map_or(&[][..], |p| &p.calls)
                        )
                    )),
                    // Some call passes the work object, or the calls are not all named.
                    _ => Ok(()),
                }
            } else if is_joint_like(m) {
                match (first, last) {
                    (Some(a), Some(b)) if a < place(i) && place(i) < b => Ok(()),
                    _ => Err(format!(
                        "joint target outside the work object's motions (a home or approach; \
                         work object {wo_name})"
                    )),
                }
            } else if matches(m) {
                Ok(())
            } else {
                Err(format!(
                    "other frame ({}; work object {wo_name})",
                    frame_label(&m.frame)
                ))
            }
        })
        .collect()
}

/// Whether `frame` is the work object `wo` (`None`: the robot base frame).
pub(super) fn in_frame(frame: &Option<FrameRef>, wo: &Option<String>) -> bool {
    match (frame, wo) {
        (None, None) => true,
        (Some(f), Some(w)) => f.name.eq_ignore_ascii_case(w),
        _ => false,
    }
}

/// Whether `call` passes a frame in scope: the work object `wo`, or any frame for
/// [`Scope::All`](super::Scope::All) (`wo` `None`).
pub(super) fn call_in_scope(call: &CallFrame, wo: &Option<Option<String>>) -> bool {
    wo.as_ref().is_none_or(|w| in_frame(&call.frame, w))
}
