//! Frame mode (the frame declarations the Cartesian targets are relative to become `C * F`,
//! every target line stays as it is) and the check of the frames and tools a caller gives
//! against the program's own.

use nalgebra::Isometry3;

use super::scope::call_in_scope;
use super::{Ctx, Verdict, increment_start, is_cartesian, is_current_position};
use crate::error::{PoseMismatch, ProgramError, Result};
use crate::model::{CallFrame, FrameRef, FrameSource, Motion, ParameterFrames, Program, Target};
use crate::rewrite::pose_edits;

/// Frame mode: every frame declaration the in-scope Cartesian targets use is moved by the
/// correction, and each motion gets its verdict ([`frame_verdict`]).
///
/// # Errors
/// [`ProgramError::NoDeclaredFrame`] when some in-scope Cartesian target is in a frame the
/// program does not declare (or in the base frame), or none uses a frame.
pub(super) fn frame_mode(
    ctx: &mut Ctx<'_>,
    wo: &Option<Option<String>>,
    scope: &[std::result::Result<(), String>],
    verdicts: &mut Vec<(Verdict, String)>,
) -> Result<()> {
    let program = ctx.program;
    let input = ctx.input;
    let (undeclared, decls) = used_frames(program, wo, scope);
    if !undeclared.is_empty() || decls.is_empty() {
        return Err(no_declared_frame(ctx, &undeclared)?);
    }
    for &i in &decls {
        let d = &program.frames[i];
        let new = input.correction * d.pose;
        let e = pose_edits(program, &d.encoding, &d.fields, &new)?;
        if !e.is_empty() {
            ctx.changed += 1;
        }
        ctx.add_edits(e)?;
    }
    for (i, m) in program.motions.iter().enumerate() {
        let v = match program.parameter_frames_of(i) {
            Some(per_call) if scope[i].is_ok() => per_call_verdict(program, m, per_call, wo)
                .unwrap_or_else(|| frame_verdict(ctx, i, m, &scope[i], verdicts)),
            _ => frame_verdict(ctx, i, m, &scope[i], verdicts),
        };
        verdicts.push(v);
    }
    Ok(())
}

/// The frame-mode verdict of a motion whose frame each call sets ([`ParameterFrames`]):
/// corrected through its frame in the calls that pass the work object (whose declaration
/// frame mode moves) and left as is in the others (another frame), the line unchanged;
/// `None` when the motion has another issue or no Cartesian target ([`frame_verdict`]
/// decides then).
fn per_call_verdict(
    program: &Program,
    m: &Motion,
    per_call: &ParameterFrames,
    wo: &Option<Option<String>>,
) -> Option<(Verdict, String)> {
    if !is_cartesian(m) || m.offset.is_some() || m.increment.is_some() {
        return None;
    }
    if m.issues.iter().any(|x| *x != per_call.issue) {
        return None;
    }
    let (moved, other): (Vec<&CallFrame>, Vec<&CallFrame>) =
        per_call.calls.iter().partition(|c| call_in_scope(c, wo));
    let mut reason = format!(
        "its work object is a routine parameter: corrected through the frame of each call \
         that passes the work object ({})",
        program.call_sites(moved)
    );
    if !other.is_empty() {
        reason.push_str(&format!(
            "; left as is in the calls with another frame ({})",
            program.call_sites(other)
        ));
    }
    Some((Verdict::CorrectedThroughFrame, reason))
}

/// The frames the in-scope Cartesian targets are in (routine parameters passed over): the
/// names without a declaration (the robot base frame among them, by that name) and the
/// declarations, each once, in the order first used.
fn used_frames(
    program: &Program,
    wo: &Option<Option<String>>,
    scope: &[std::result::Result<(), String>],
) -> (Vec<String>, Vec<usize>) {
    let mut undeclared: Vec<String> = Vec::new();
    let mut decls: Vec<usize> = Vec::new();
    for (i, m) in program.motions.iter().enumerate() {
        if scope[i].is_err() || !is_cartesian(m) {
            continue;
        }
        if m.frame_source == FrameSource::Parameter {
            // The work objects the calls pass, where each call names one: those in scope.
            for c in program.parameter_frames_of(i).map_or(&[][..], |p| &p.calls) {
                if call_in_scope(c, wo) {
                    use_frame(&c.frame, &mut undeclared, &mut decls);
                }
            }
            continue;
        }
        use_frame(&m.frame, &mut undeclared, &mut decls);
    }
    (undeclared, decls)
}

/// Adds `frame` to the frames frame mode moves: its declaration, or its name when the program
/// does not declare it.
fn use_frame(frame: &Option<FrameRef>, undeclared: &mut Vec<String>, decls: &mut Vec<usize>) {
    let name = match frame {
        Some(FrameRef { decl: Some(d), .. }) => {
            if !decls.contains(d) {
                decls.push(*d);
            }
            return;
        }
        Some(FrameRef { name, decl: None }) => name.clone(),
        None => "the robot base frame".to_string(),
    };
    if !undeclared.contains(&name) {
        undeclared.push(name);
    }
}

/// The refusal of frame mode: which frames the targets use, and the corrected frame in the
/// controller's notation (or `C` itself, with how to get the corrected frame printed).
fn no_declared_frame(ctx: &Ctx<'_>, undeclared: &[String]) -> Result<ProgramError> {
    let input = ctx.input;
    let dialect = ctx.program.dialect;
    let first = undeclared.first().cloned();
    let f = first
        .as_ref()
        .and_then(|n| input.frames.get(n).copied())
        .unwrap_or_else(Isometry3::identity);
    let known = first.as_ref().is_some_and(|n| input.frames.contains_key(n));
    let frame_text = if undeclared.is_empty() {
        "no Cartesian target uses a frame".to_string()
    } else {
        format!("targets use {}", undeclared.join(", "))
    };
    let notation = if known || first.as_deref() == Some("the robot base frame") || first.is_none() {
        dialect.notation(&(input.correction * f))
    } else {
        format!(
            "{} (this is C; the corrected frame is C * {}: give --frame {}=frame.json to print it)",
            dialect.notation(input.correction),
            first.clone().unwrap_or_default(),
            first.unwrap_or_default()
        )
    };
    Ok(ProgramError::NoDeclaredFrame {
        reason: frame_text,
        notation,
    })
}

/// The frame-mode verdict of motion `i` (`verdicts` holds those of the motions before it):
/// out of scope, the robot's current position, an increment (right when it starts from a
/// corrected point), a joint target or a target not stated (not frame-relative), a motion
/// the reader flagged, else corrected through its frame.
fn frame_verdict(
    ctx: &mut Ctx<'_>,
    i: usize,
    m: &Motion,
    scope: &std::result::Result<(), String>,
    verdicts: &[(Verdict, String)],
) -> (Verdict, String) {
    let program = ctx.program;
    if let Err(why) = scope {
        return (Verdict::LeftAsIs, why.clone());
    }
    if let Target::Unknown(text) = &m.target
        && is_current_position(text)
    {
        return (
            Verdict::LeftAsIs,
            format!("'{text}' is where the robot already is: nothing to correct"),
        );
    }
    if m.increment.is_some() && m.issues.is_empty() {
        // The frame moves and the targets stay: whatever the controller does with an
        // increment in the frame's or the tool's axes (turns included), it does the same
        // in the corrected frame, if the increment starts from a corrected point.
        return match increment_start(program, i, verdicts) {
            Err(why) => (Verdict::NotCorrected, why),
            Ok(()) => (Verdict::CorrectedThroughFrame, String::new()),
        };
    }
    if !is_cartesian(m) {
        if matches!(m.target, Target::Joints(_)) {
            let at = program.motion_location(m);
            ctx.note(
                at,
                "joint target: not frame-relative, left unchanged in frame mode".into(),
            );
        }
        return (
            Verdict::NotCorrected,
            match &m.target {
                Target::Unknown(text) => format!(
                    "target '{text}' is not stated in the program (held by the controller \
                     or computed at run time)"
                ),
                _ => "joint target: not frame-relative, left unchanged in frame mode \
                      (use --mode targets to re-solve it)"
                    .into(),
            },
        );
    }
    // Only issues that a frame correction does not make right remain.
    if !m.issues.is_empty() {
        return (
            Verdict::NotCorrected,
            format!("moves with its frame, but: {}", m.issues.join("; ")),
        );
    }
    (Verdict::CorrectedThroughFrame, String::new())
}

/// Largest difference between a given frame or tool and the program's own declaration that
/// counts as the same value: the micrometre and 1e-5 deg a corrected pose is written with.
pub const SAME_POSE_TOLERANCE: (f64, f64) = (1e-6, 1e-5 * std::f64::consts::PI / 180.0);

/// A frame or tool value the caller gives, and where it comes from.
#[derive(Debug, Clone, Copy)]
pub struct GivenPose<'a> {
    /// The name the program uses for it (a frame), or `None` for "the tool the program's
    /// motions use".
    pub name: Option<&'a str>,
    /// `base_from_frame` or `flange_from_tcp`, metres.
    pub pose: &'a Isometry3<f64>,
    /// Where it comes from, as the user would look for it (`--frame rdkWObj`, `the cell's
    /// base_from_object`, `--tool`).
    pub from: &'a str,
}

/// The program's own frames and tool are the truth for the program: every `given` frame
/// that the program also declares, and a given tool where the program's motions use one
/// declared tool, must equal the program's value (to [`SAME_POSE_TOLERANCE`]).
///
/// # Errors
/// [`ProgramError::Mismatch`] naming both values and where each comes from.
pub fn check_given_poses(program: &Program, given: &[GivenPose<'_>]) -> Result<()> {
    let dialect = program.dialect;
    for g in given {
        let (kind, decl) = match g.name {
            Some(name) => {
                // The declaration the motions use under that name (an assignment first).
                let d = program
                    .motions
                    .iter()
                    .filter_map(|m| m.frame.as_ref())
                    .find(|f| f.name.eq_ignore_ascii_case(name))
                    .and_then(|f| f.decl)
                    .or_else(|| {
                        program
                            .frames
                            .iter()
                            .position(|f| f.name.eq_ignore_ascii_case(name))
                    })
                    .and_then(|i| program.frames.get(i));
                ("frame", d)
            }
            None => {
                let mut used = program
                    .motions
                    .iter()
                    .filter_map(|m| m.tool.as_ref())
                    .filter_map(|t| t.decl);
                let first = used.next();
                let single = first.filter(|f| used.all(|d| d == *f));
                ("tool", single.and_then(|i| program.tools.get(i)))
            }
        };
        let Some(d) = decl else { continue };
        let diff = d.pose.inverse() * g.pose;
        let (dt, dr) = (diff.translation.vector.norm(), diff.rotation.angle());
        if dt > SAME_POSE_TOLERANCE.0 || dr > SAME_POSE_TOLERANCE.1 {
            let file = program.files.get(d.file).map_or("", |f| f.name.as_str());
            return Err(ProgramError::Mismatch(Box::new(PoseMismatch {
                kind,
                name: d.name.clone(),
                program_value: dialect.notation(&d.pose),
                program_at: format!("{file}:{}", d.line),
                given_value: dialect.notation(g.pose),
                given_from: g.from.to_string(),
                difference: format!("{:.3} mm, {:.4} deg", dt * 1e3, dr.to_degrees()),
            })));
        }
    }
    Ok(())
}
