//! Targets mode: each motion's targets moved by the correction in their frame (Cartesian
//! targets and increments), joint targets re-solved, and the configuration data recomputed
//! from the joints that reach them.

use nalgebra::Isometry3;

use super::{
    Ctx, Note, OFFSET_TOLERANCE_M, Verdict, increment_start, is_current_position,
    joint_change_bound, resolve_joints,
};
use crate::config;
use crate::error::{Location, ProgramError, Result};
use crate::model::{
    CartesianTarget, Configuration, FrameRef, Increment, IncrementFrame, JointTarget, Motion, Span,
    Target, TargetOffset,
};
use crate::rewrite::{ByteEdit, joint_edits, number_edit_within, pose_edits};

impl Ctx<'_> {
    pub(super) fn note(&mut self, at: Location, message: String) {
        self.notes.push(Note {
            file: at.file,
            line: at.line,
            message,
        });
    }

    fn printed(&self, span: &Span) -> String {
        self.program
            .files
            .get(span.file())
            .and_then(|f| f.bytes.get(span.byte_start()..span.byte_end()))
            .map(|b| String::from_utf8_lossy(b).into_owned())
            .unwrap_or_default()
    }

    /// Recomputes the joint-angle parts of `config` from the controller joints `q` with which
    /// the corrected target is reached (see [`crate::config`]), adds the edits and says what
    /// changed and what was not re-checked.
    fn reconfigure(&mut self, config: &Configuration, q: &[f64]) -> String {
        match config {
            Configuration::None => String::new(),
            Configuration::Kuka { s, t, t_span, .. } => {
                self.reconfigure_kuka(s.is_some(), *t, t_span.as_ref(), q)
            }
            Configuration::Abb { cf, spans } => self.reconfigure_abb(cf, spans, q),
            Configuration::Stated { text, .. } => {
                self.program.dialect.recheck_configuration(text, q)
            }
            Configuration::Fanuc { text, span } => self.reconfigure_fanuc(text, span, q),
        }
    }

    /// KUKA: the turn bits `T` recomputed from A1..A6 (rewritten where they changed); `S`
    /// (stated or not: `has_s`) is kept.
    fn reconfigure_kuka(
        &mut self,
        has_s: bool,
        t: Option<u32>,
        t_span: Option<&Span>,
        q: &[f64],
    ) -> String {
        let deg = |i: usize| q.get(i).map_or(f64::NAN, |v| v.to_degrees());
        let new_t = config::kuka_turn(q);
        let s_note = if has_s {
            "; S kept (not re-checked)"
        } else {
            ""
        };
        match (t, t_span) {
            (Some(old), Some(span)) if old != new_t => {
                let printed = self.printed(span);
                let text = config::kuka_bits_text(&printed, new_t);
                self.byte_edits.push(ByteEdit {
                    span: *span,
                    text: text.clone().into_bytes(),
                });
                format!(
                    "T changed from {printed} to {text}: the corrected target is reached \
                     with A1..A6 = ({:.2}, {:.2}, {:.2}, {:.2}, {:.2}, {:.2}) deg{s_note}",
                    deg(0),
                    deg(1),
                    deg(2),
                    deg(3),
                    deg(4),
                    deg(5)
                )
            }
            (Some(_), Some(_)) => format!("T re-checked, unchanged{s_note}"),
            _ => format!("no T printed{s_note}"),
        }
    }

    /// ABB: `cf1`, `cf4`, `cf6` recomputed from axes 1, 4, 6 (rewritten where they changed);
    /// `cfx` is kept.
    fn reconfigure_abb(&mut self, cf: &[i32; 4], spans: &[Span; 4], q: &[f64]) -> String {
        let deg = |i: usize| q.get(i).map_or(f64::NAN, |v| v.to_degrees());
        let Some(new) = config::abb_cf(q) else {
            return "configuration not re-checked".into();
        };
        let mut changed = Vec::new();
        for (k, name) in ["cf1", "cf4", "cf6"].iter().enumerate() {
            if cf[k] != new[k] {
                self.byte_edits.push(ByteEdit {
                    span: spans[k],
                    text: new[k].to_string().into_bytes(),
                });
                changed.push(format!("{name} {} -> {}", cf[k], new[k]));
            }
        }
        if changed.is_empty() {
            "cf1, cf4, cf6 re-checked, unchanged; cfx kept (not re-checked)".into()
        } else {
            format!(
                "{} (axes 1, 4, 6 at {:.2}, {:.2}, {:.2} deg); cfx kept (not re-checked)",
                changed.join(", "),
                deg(0),
                deg(3),
                deg(5)
            )
        }
    }

    /// Fanuc: the turn numbers of `CONFIG` recomputed from J1, J4, J6 (rewritten where they
    /// changed); flip/up/top are kept.
    fn reconfigure_fanuc(&mut self, text: &str, span: &Span, q: &[f64]) -> String {
        let deg = |i: usize| q.get(i).map_or(f64::NAN, |v| v.to_degrees());
        let (Some(old), Some(new)) = (config::fanuc_printed_turns(text), config::fanuc_turns(q))
        else {
            return "configuration not re-checked".into();
        };
        if old == new {
            return "turn numbers re-checked, unchanged; flip/up/top kept (not re-checked)".into();
        }
        let Some(new_text) = config::fanuc_config_text(text, new) else {
            return "configuration not re-checked".into();
        };
        // The span covers the CONFIG string without its quotes.
        let printed = self.printed(span);
        let replaced = printed.replacen(text, &new_text, 1);
        self.byte_edits.push(ByteEdit {
            span: *span,
            text: replaced.into_bytes(),
        });
        format!(
            "CONFIG turn numbers changed from '{text}' to '{new_text}' (J1, J4, J6 at \
             {:.2}, {:.2}, {:.2} deg); flip/up/top kept (not re-checked)",
            deg(0),
            deg(3),
            deg(5)
        )
    }

    /// `base_from_frame` of a motion's frame; `Ok(Err(reason))` when the frame has no value
    /// (an error when strict).
    fn frame_pose(
        &self,
        frame: &Option<FrameRef>,
        at: &Location,
    ) -> Result<std::result::Result<Isometry3<f64>, String>> {
        let Some(f) = frame else {
            return Ok(Ok(Isometry3::identity()));
        };
        if self.prefer_given
            && let Some(p) = self.input.frames.get(&f.name)
        {
            return Ok(Ok(*p));
        }
        if let Some(i) = f.decl
            && let Some(d) = self.program.frames.get(i)
        {
            return Ok(Ok(d.pose));
        }
        if let Some(p) = self.input.frames.get(&f.name) {
            return Ok(Ok(*p));
        }
        let reason = format!(
            "the target is in frame '{}', which the program does not define; give it with --frame {}=frame.json",
            f.name, f.name
        );
        if self.strict {
            return Err(ProgramError::Correction {
                at: at.clone(),
                reason,
            });
        }
        Ok(Err(reason))
    }

    /// Moves one Cartesian target; `Ok(Err(reason))` when it cannot be moved exactly.
    fn cartesian(
        &mut self,
        t: &CartesianTarget,
        motion: &Motion,
        at: &Location,
        reached: Option<&[f64]>,
        base_pose: Option<&Isometry3<f64>>,
    ) -> Result<std::result::Result<(), String>> {
        let f = match self.frame_pose(&motion.frame, at)? {
            Ok(f) => f,
            Err(reason) => return Ok(Err(reason)),
        };
        // M = F^-1 C F: the correction seen in the motion's frame.
        let m = f.inverse() * self.input.correction * f;
        if let Some(TargetOffset::InFrame(d)) = motion.offset {
            // The program adds `d` (frame axes) to the moved target at run time: it lands on
            // Translation(d) * M * p, the corrected cell wants M * Translation(d) * p =
            // Translation(R_M d) * M * p.
            let miss = (m.rotation * d - d).norm();
            if miss > OFFSET_TOLERANCE_M {
                return Ok(Err(format!(
                    "the offset ({:.3}, {:.3}, {:.3}) mm is added in the frame's axes after the \
                     target and is not turned by the correction: the robot would miss the \
                     corrected point by {:.3} mm; correct the frame instead (--mode frame) or \
                     rewrite the offset",
                    d.x * 1e3,
                    d.y * 1e3,
                    d.z * 1e3,
                    miss * 1e3
                )));
            }
        }
        // A pose the check used instead of `C * V` (a turn about a free tool axis) is written
        // as given, in the motion's frame.
        let new = match base_pose {
            Some(p) => f.inverse() * p,
            None => m * t.pose,
        };
        let e = pose_edits(self.program, &t.encoding, &t.fields, &new)?;
        if !e.is_empty() {
            self.changed += 1;
            if t.config != Configuration::None {
                let at = self.program.line_location(t.decl_file, t.decl_line);
                let name = t.name.as_deref().unwrap_or("target");
                let controller = match (reached, self.input.robot) {
                    (Some(q), Some(robot)) => robot.controller_from_model(q).ok(),
                    _ => None,
                };
                let message = match controller {
                    Some(q) => self.reconfigure(&t.config, &q),
                    None => "configuration not re-checked".to_string(),
                };
                self.note(at, format!("{name}: {message}"));
            }
        }
        self.add_edits(e)?;
        Ok(Ok(()))
    }

    /// Corrects an increment from where the robot is, the start having been corrected: in
    /// the tool's axes it is unchanged (`C * S * T(d)`); in the frame's axes `F`, the
    /// corrected cell needs `T(d') = M T(d) M^-1 = T(R_M d)` with `M = F^-1 C F`, i.e. the
    /// increment turned by the correction's rotation seen in the frame, not shifted.
    /// `Ok(Err(reason))` when that cannot be written exactly.
    fn increment(
        &mut self,
        inc: &Increment,
        motion: &Motion,
        at: &Location,
    ) -> Result<std::result::Result<(), String>> {
        if inc.frame == IncrementFrame::Tool {
            return Ok(Ok(()));
        }
        if inc.rotates {
            return Ok(Err(
                "the increment also turns the tool in the frame's axes: how the controller \
                 composes that turn with the corrected start is not modelled"
                    .into(),
            ));
        }
        let f = match self.frame_pose(&motion.frame, at)? {
            Ok(f) => f,
            Err(reason) => return Ok(Err(reason)),
        };
        let m = f.inverse() * self.input.correction * f;
        let turned = m.rotation * inc.vector();
        let mut edits = Vec::new();
        for (k, axis) in ["X", "Y", "Z"].iter().enumerate() {
            let value = turned[k] / inc.metres_per_unit;
            // Half a micrometre, in the file's unit.
            let tolerance = 0.5e-6 / inc.metres_per_unit;
            match &inc.translation[k] {
                Some(field) => edits.extend(number_edit_within(field, value, tolerance)),
                None if value.abs() > tolerance => {
                    return Ok(Err(format!(
                        "the increment turned by the correction needs a {axis} component of \
                         {:.4} mm, which the program does not print (write it, even as 0, to \
                         have it corrected)",
                        turned[k] * 1e3
                    )));
                }
                None => {}
            }
        }
        if !edits.is_empty() {
            self.changed += 1;
        }
        self.add_edits(edits)?;
        Ok(Ok(()))
    }

    /// Re-solves one joint target; `Ok(Err(reason))` when it cannot be.
    fn joints(
        &mut self,
        j: &JointTarget,
        at: &Location,
    ) -> Result<std::result::Result<(), String>> {
        let refuse = |strict: bool, reason: String| {
            if strict {
                Err(ProgramError::Correction {
                    at: at.clone(),
                    reason,
                })
            } else {
                Ok(Err(reason))
            }
        };
        let Some(robot) = self.input.robot else {
            return refuse(
                self.strict,
                "a joint target needs the robot (--robot) to be corrected".into(),
            );
        };
        let n = robot.n_joints();
        if j.joints.len() < n {
            return refuse(
                self.strict,
                format!(
                    "the joint target has {} values, the robot {} joints",
                    j.joints.len(),
                    n
                ),
            );
        }
        // The program holds the controller's values; FK and IK run on the model's.
        let q_controller = &j.joints[..n];
        let q = match robot.model_from_controller(q_controller) {
            Ok(q) => q,
            Err(e) => return Ok(Err(format!("the joint target cannot be posed: {e}"))),
        };
        let flange = match robot.fk_flange(&q) {
            Ok(f) => f,
            Err(e) => return Ok(Err(format!("the joint target cannot be posed: {e}"))),
        };
        let base = *robot.base();
        let target = base * self.input.correction * base.inverse() * flange;
        let new_q = match resolve_joints(robot, &target, &q)
            .and_then(|q| robot.controller_from_model(&q).map_err(|e| e.to_string()))
        {
            Ok(q) => q,
            Err(e) => {
                return Ok(Err(format!(
                    "the corrected joint target cannot be solved (singular or out of the \
                     model's limits?): {e}; its joints are left as printed"
                )));
            }
        };
        let bound = joint_change_bound(self.input.correction);
        for (i, (a, b)) in q_controller.iter().zip(&new_q).enumerate() {
            if (a - b).abs() > bound {
                self.note(
                    at.clone(),
                    format!(
                        "joint {} changes by {:.3} deg, more than the correction requires ({:.3} deg)",
                        i + 1,
                        (b - a).to_degrees(),
                        bound.to_degrees()
                    ),
                );
            }
        }
        let e = joint_edits(&j.fields[..n.min(j.fields.len())], j.unit, &new_q);
        if !e.is_empty() {
            self.changed += 1;
        }
        self.add_edits(e)?;
        Ok(Ok(()))
    }

    /// Moves a motion's end point and via point, all or nothing (a failed via point undoes
    /// its end point); `reached` and `pose` belong to the end point. `Ok(Some(reason))` when
    /// one of them cannot be moved exactly (nothing of the motion is then edited).
    fn motion_targets(
        &mut self,
        m: &Motion,
        at: &Location,
        reached: Option<&[f64]>,
        pose: Option<&Isometry3<f64>>,
    ) -> Result<Option<String>> {
        let mark = (
            self.edits.len(),
            self.byte_edits.len(),
            self.notes.len(),
            self.changed,
        );
        let mut failed = None;
        for (k, t) in std::iter::once(&m.target).chain(m.via.iter()).enumerate() {
            // The reached joints belong to the motion's end point, not its via point.
            let (reached, pose) = if k == 0 {
                (reached, pose)
            } else {
                (None, None)
            };
            let outcome = match t {
                Target::Cartesian(c) => self.cartesian(c, m, at, reached, pose)?,
                Target::Joints(j) => self.joints(j, at)?,
                Target::Unknown(text) => {
                    Err(format!("via point '{text}' is not stated in the program"))
                }
            };
            if let Err(why) = outcome {
                failed = Some(why);
                break;
            }
        }
        if failed.is_some() {
            self.edits.truncate(mark.0);
            self.byte_edits.truncate(mark.1);
            self.notes.truncate(mark.2);
            self.changed = mark.3;
        }
        Ok(failed)
    }
}

/// Targets mode: one verdict per motion pushed to `verdicts`, in program order (see
/// [`target_verdict`]).
pub(super) fn targets_mode(
    ctx: &mut Ctx<'_>,
    scope: &[std::result::Result<(), String>],
    reached: &[Option<Vec<f64>>],
    poses: &[Option<Isometry3<f64>>],
    verdicts: &mut Vec<(Verdict, String)>,
) -> Result<()> {
    // One scope entry per motion of the program.
    for (i, in_scope) in scope.iter().enumerate() {
        let ends = (
            reached.get(i).and_then(|q| q.as_deref()),
            poses.get(i).and_then(Option::as_ref),
        );
        let v = target_verdict(ctx, i, in_scope, ends, verdicts)?;
        verdicts.push(v);
    }
    Ok(())
}

/// The targets-mode verdict of motion `i` (`verdicts` holds those of the motions before it):
/// out of scope, flagged by the reader, the robot's current position, an increment, a
/// target not stated, or its targets moved ([`Ctx::motion_targets`]); `ends` are the reached
/// joints and the pose to write for its end point.
fn target_verdict(
    ctx: &mut Ctx<'_>,
    i: usize,
    scope: &std::result::Result<(), String>,
    ends: (Option<&[f64]>, Option<&Isometry3<f64>>),
    verdicts: &[(Verdict, String)],
) -> Result<(Verdict, String)> {
    let program = ctx.program;
    let m = &program.motions[i];
    if let Err(why) = scope {
        return Ok((Verdict::LeftAsIs, why.clone()));
    }
    let at = program.motion_location(m);
    if !m.issues.is_empty() {
        return Ok((Verdict::NotCorrected, m.issues.join("; ")));
    }
    if let Target::Unknown(text) = &m.target
        && is_current_position(text)
    {
        return Ok((
            Verdict::LeftAsIs,
            format!("'{text}' is where the robot already is: nothing to correct"),
        ));
    }
    if let Some(inc) = &m.increment {
        let outcome = match increment_start(program, i, verdicts) {
            Err(why) => Err(why),
            Ok(()) => ctx.increment(inc, m, &at)?,
        };
        return Ok(match outcome {
            Ok(()) => (Verdict::Corrected, String::new()),
            Err(why) => (Verdict::NotCorrected, why),
        });
    }
    if let Target::Unknown(text) = &m.target {
        ctx.note(
            at.clone(),
            format!("target '{text}' is not stated in the program; not corrected"),
        );
        return Ok((
            Verdict::NotCorrected,
            format!(
                "target '{text}' is not stated in the program (held by the controller or \
                 computed at run time)"
            ),
        ));
    }
    Ok(match ctx.motion_targets(m, &at, ends.0, ends.1)? {
        None => (Verdict::Corrected, String::new()),
        Some(why) => (Verdict::NotCorrected, why),
    })
}
