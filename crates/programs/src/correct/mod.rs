//! Applying a base-frame correction to a program.
//!
//! The correction `C` maps the virtual (programmed) cell to the real one, both in the robot
//! base frame: `real = C * virtual` (the `{"matrix": [[..4x4..]]}` metre transform).
//!
//! - [`Mode::Targets`]: every Cartesian target (and via point) given in frame `F`
//!   (`base_from_frame`) becomes `F^-1 * C * F * target` and is written back in `F`, in the
//!   notation and precision it was printed with. `F` is the program's declaration of the frame,
//!   else the one given by the caller ([`CorrectionInput::frames`], by the name `program show`
//!   prints), else the target is an error naming the frame and the line. A target in no frame
//!   is in the base frame (`F = I`). Every joint target is re-solved: its TCP pose by FK,
//!   moved by `C`, then IK warm-started from the original joints ([`resolve_joints`]), so the
//!   arm stays on its branch. The tool does not change the result (`C * (flange * tool) =
//!   (C * flange) * tool`), so the flange pose is moved. A joint that changes by more than
//!   [`joint_change_bound`] is reported with its line. The program's joint values are the
//!   controller's (KUKA A1..A6, Fanuc J1..J6 with its J2/J3 coupling): they are mapped to the
//!   robot model's by [`Robot::model_from_controller`] before FK and back by
//!   [`Robot::controller_from_model`] before they are written (identity for a model that
//!   states no controller convention).
//! - [`Mode::Frame`]: the frame declarations the Cartesian targets are relative to become
//!   `C * F`; every target line stays byte-identical. A program whose Cartesian targets are not
//!   all in a declared frame is refused ([`ProgramError::NoDeclaredFrame`], with the corrected
//!   frame in the controller's notation). Joint targets are not frame-relative and are left as
//!   they are (reported).
//!
//! Configuration data: URScript has none. A Cartesian target carries no joints, so [`correct`]
//! keeps the configuration data of a changed target and reports it as "configuration not
//! re-checked". [`correct_with_reached`] is given the joints with which a check of the corrected
//! program reaches each target (what `robocal calibrate --program` has): from them it
//! recomputes the parts that depend on single joint angles (KUKA `T`; ABB `cf1`, `cf4`, `cf6`;
//! Fanuc's turn numbers; see [`crate::config`]), rewrites those that changed and keeps the
//! geometry-dependent rest (KUKA `S`, ABB `cfx`, Fanuc flip/up/top), saying so per target.
//! Joint targets carry no configuration data in these dialects. Configuration data stated apart
//! from the target and shared by several (Yaskawa `///RCONF`, [`Configuration::Stated`]) is
//! never rewritten; its dialect's [`crate::Dialect::recheck_configuration`] says per target
//! whether the reached joints agree.

use std::collections::HashMap;

use nalgebra::Isometry3;
use robocal_kinematics::Robot;

use crate::config;
use crate::dialect::dialect_by_name;
use crate::error::{Location, PoseMismatch, ProgramError, Result};
use crate::model::{
    CartesianTarget, Configuration, FrameRef, FrameSource, Increment, IncrementFrame, JointTarget,
    Motion, MoveKind, Program, Span, Target, TargetOffset,
};
use crate::rewrite::{
    ByteEdit, NumberEdit, apply_edits, joint_edits, number_edit_within, pose_edits,
};

/// How a correction is applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Move every target (the default).
    #[default]
    Targets,
    /// Move only the frame declarations.
    Frame,
}

impl Mode {
    /// Every mode, in the order the help lists them.
    pub const ALL: [Mode; 2] = [Mode::Targets, Mode::Frame];

    /// The mode's name as `--mode` and the cell file's `mode` take it.
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Targets => "targets",
            Mode::Frame => "frame",
        }
    }
}

impl std::fmt::Display for Mode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Mode {
    type Err = ProgramError;
    fn from_str(s: &str) -> Result<Mode> {
        match s.trim() {
            "targets" => Ok(Mode::Targets),
            "frame" => Ok(Mode::Frame),
            other => Err(ProgramError::InvalidInput {
                field: "--mode".into(),
                reason: format!("unknown mode '{other}' (known: targets, frame)"),
            }),
        }
    }
}

/// Which motions a correction moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scope {
    /// Only the motions in the registered work object's frame (named by
    /// [`CorrectionOptions::work_object`], else the program's one work-object frame), and the
    /// joint targets between the first and the last of them; every other motion (homes, other
    /// frames) stays byte-identical and is listed as left as is. The default.
    #[default]
    WorkObject,
    /// Every motion.
    All,
}

impl Scope {
    /// Every scope, in the order `--scope` lists them.
    pub const ALL: [Scope; 2] = [Scope::WorkObject, Scope::All];

    /// `work-object` or `all`.
    pub fn as_str(self) -> &'static str {
        match self {
            Scope::WorkObject => "work-object",
            Scope::All => "all",
        }
    }
}

impl std::fmt::Display for Scope {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Scope {
    type Err = ProgramError;
    fn from_str(s: &str) -> Result<Scope> {
        Scope::ALL
            .into_iter()
            .find(|k| k.as_str() == s.trim())
            .ok_or_else(|| ProgramError::InvalidInput {
                field: "--scope".into(),
                reason: format!("unknown scope '{s}' (known: work-object, all)"),
            })
    }
}

/// How [`correct_motions`] chooses and treats the motions.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct CorrectionOptions {
    /// Which motions move.
    pub scope: Scope,
    /// The registered work object's frame as the program names it (`rdkWObj`, `UF1`,
    /// `BASE_DATA[1]`, `$BASE`; `base` for the robot base frame), compared without case.
    /// `None`: the one frame other than the robot base that the program's Cartesian motions
    /// use (the robot base frame when they use none); several are an error.
    pub work_object: Option<String>,
    /// Use the caller's frame ([`CorrectionInput::frames`]) even where the program declares
    /// the frame (by default the program's declaration is used; see [`check_given_poses`]).
    pub prefer_given: bool,
}

/// The verdict on one motion after a correction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Its target (or via point) was moved exactly by the correction.
    Corrected,
    /// It moves exactly with its corrected frame declaration (frame mode); its line is
    /// unchanged.
    CorrectedThroughFrame,
    /// Out of scope (another frame, a home, a joint target outside the work object): its
    /// bytes are unchanged and the robot does there what it did before.
    LeftAsIs,
    /// In scope but not corrected exactly; the reason says why and what the robot does.
    NotCorrected,
}

impl Verdict {
    /// Every verdict, in report order.
    pub const ALL: [Verdict; 4] = [
        Verdict::Corrected,
        Verdict::CorrectedThroughFrame,
        Verdict::LeftAsIs,
        Verdict::NotCorrected,
    ];

    /// `corrected`, `corrected_through_frame`, `left_as_is` or `not_corrected`.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Corrected => "corrected",
            Verdict::CorrectedThroughFrame => "corrected_through_frame",
            Verdict::LeftAsIs => "left_as_is",
            Verdict::NotCorrected => "not_corrected",
        }
    }
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One motion's verdict, by program line and target name.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MotionVerdict {
    /// Index into [`Program::motions`] (file order).
    pub motion: usize,
    /// File name as given.
    pub file: String,
    /// 1-based line of the motion instruction in `file`.
    pub line: usize,
    /// The target's name (`p10`, `XP1`, `P[3]`), its text when the program does not state
    /// it, `""` for an inline target.
    pub name: String,
    /// The frame as the program names it (`base` for the robot base frame).
    pub frame: String,
    /// How the frame was found: `base`, `declared`, `assigned` (a run-time assignment) or
    /// `external` (the caller's value).
    pub frame_source: &'static str,
    /// The tool as the program names it (`-` when it names none).
    pub tool: String,
    /// `joint`, `linear`, `circular`, or the form (`relative`, `offset`, `triggered`,
    /// `search`, `process`, `spline`).
    pub kind: &'static str,
    /// The verdict.
    pub verdict: Verdict,
    /// Why (empty for an exact correction without remark).
    pub reason: String,
}

/// What the correction needs besides the program.
#[derive(Debug, Clone, Copy)]
pub struct CorrectionInput<'a> {
    /// `C`: real = C * virtual, robot base frame, metres.
    pub correction: &'a Isometry3<f64>,
    /// Frames the program uses but does not define, `base_from_frame`, by name
    /// (`BASE_DATA[1]`, `UF1`, a wobjdata name).
    pub frames: &'a HashMap<String, Isometry3<f64>>,
    /// The robot, for joint targets (its base is `world_from_base`; its tool is not needed).
    pub robot: Option<&'a Robot>,
}

/// A remark about one line of the corrected program.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Note {
    /// File name as given.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// What to know.
    pub message: String,
}

/// One corrected file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CorrectedFile {
    /// The file name without its directory (write it under this name).
    pub file_name: String,
    /// The new bytes.
    pub bytes: Vec<u8>,
}

/// The result of [`correct`].
#[derive(Debug, Clone, PartialEq)]
pub struct Corrected {
    /// Every file of the program (changed or not), in the program's order.
    pub files: Vec<CorrectedFile>,
    /// Remarks by line (configuration not re-checked, large joint changes, ...).
    pub notes: Vec<Note>,
    /// Number of targets (and via points) or frames whose numbers changed.
    pub changed: usize,
    /// One verdict per motion, in [`Program::motions`] order.
    pub motions: Vec<MotionVerdict>,
    /// The work object's frame the scope was taken from (`base` for the robot base frame;
    /// `None` with [`Scope::All`]).
    pub work_object: Option<String>,
}

impl Corrected {
    /// How many motions have verdict `v`.
    pub fn count(&self, v: Verdict) -> usize {
        self.motions.iter().filter(|m| m.verdict == v).count()
    }

    /// The motions in scope that were not corrected exactly.
    pub fn not_corrected(&self) -> impl Iterator<Item = &MotionVerdict> {
        self.motions
            .iter()
            .filter(|m| m.verdict == Verdict::NotCorrected)
    }

    /// Whether every motion in scope was corrected exactly.
    pub fn fully_corrected(&self) -> bool {
        self.not_corrected().next().is_none()
    }
}

fn check_rigid(field: &str, t: &Isometry3<f64>) -> Result<()> {
    let m = t.to_homogeneous();
    if m.iter().any(|v| !v.is_finite()) {
        return Err(ProgramError::InvalidInput {
            field: field.into(),
            reason: "not finite".into(),
        });
    }
    Ok(())
}

/// The largest joint change (rad) a correction `C` can require before it is reported:
/// `1 deg + 4 * (angle(C) + |t(C)| / 0.2 m)`. A larger change means the IK left the original
/// branch or passed near a singularity.
pub fn joint_change_bound(c: &Isometry3<f64>) -> f64 {
    1f64.to_radians() + 4.0 * (c.rotation.angle() + c.translation.vector.norm() / 0.2)
}

/// Inverse kinematics for one joint target: the joints reaching `world_from_flange` (no tool),
/// warm-started from `seed`. The one place this crate calls the IK library.
///
/// # Errors
/// A message when the IK does not converge.
pub fn resolve_joints(
    robot: &Robot,
    world_from_flange: &Isometry3<f64>,
    seed: &[f64],
) -> std::result::Result<Vec<f64>, String> {
    let flange_robot = robot
        .clone()
        .with_tool(Isometry3::identity())
        .map_err(|e| e.to_string())?;
    let kind = robocal_ik::SolverKind::Single(robocal_ik::StepRuleKind::Lm);
    let mut solver = kind
        .build(flange_robot, &kind.default_config())
        .map_err(|e| e.to_string())?;
    let s = solver
        .solve(world_from_flange, Some(seed))
        .map_err(|e| e.to_string())?;
    Ok(s.q)
}

struct Ctx<'a> {
    program: &'a Program,
    input: CorrectionInput<'a>,
    /// Missing inputs (an undefined frame, no robot for a joint target) are errors, not
    /// verdicts (the behaviour of [`correct`]).
    strict: bool,
    /// The caller's frames before the program's declarations.
    prefer_given: bool,
    edits: Vec<NumberEdit>,
    byte_edits: Vec<ByteEdit>,
    notes: Vec<Note>,
    changed: usize,
}

impl Ctx<'_> {
    fn note(&mut self, at: Location, message: String) {
        self.notes.push(Note {
            file: at.file,
            line: at.line,
            message,
        });
    }

    fn printed(&self, span: &Span) -> String {
        self.program
            .files
            .get(span.file)
            .and_then(|f| f.bytes.get(span.byte_start..span.byte_end))
            .map(|b| String::from_utf8_lossy(b).into_owned())
            .unwrap_or_default()
    }

    /// Recomputes the joint-angle parts of `config` from the controller joints `q` with which
    /// the corrected target is reached (see [`crate::config`]), adds the edits and says what
    /// changed and what was not re-checked.
    fn reconfigure(&mut self, config: &Configuration, q: &[f64]) -> String {
        let deg = |i: usize| q.get(i).map_or(f64::NAN, |v| v.to_degrees());
        match config {
            Configuration::None => String::new(),
            Configuration::Kuka { s, t, t_span, .. } => {
                let new_t = config::kuka_turn(q);
                let s_note = if s.is_some() {
                    "; S kept (not re-checked)"
                } else {
                    ""
                };
                match (t, t_span) {
                    (Some(old), Some(span)) if *old != new_t => {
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
            Configuration::Abb { cf, spans } => {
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
            Configuration::Stated { text, .. } => match dialect_by_name(self.program.dialect) {
                Ok(d) => d.recheck_configuration(text, q),
                Err(_) => "configuration not re-checked".into(),
            },
            Configuration::Fanuc { text, span } => {
                let (Some(old), Some(new)) =
                    (config::fanuc_printed_turns(text), config::fanuc_turns(q))
                else {
                    return "configuration not re-checked".into();
                };
                if old == new {
                    return "turn numbers re-checked, unchanged; flip/up/top kept (not re-checked)"
                        .into();
                }
                let Some(new_text) = config::fanuc_config_text(text, new) else {
                    return "configuration not re-checked".into();
                };
                // The span covers the CONFIG string without its quotes.
                let printed = self.printed(span);
                let replaced = printed.replacen(text.as_str(), &new_text, 1);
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
        }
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
        self.edits.extend(e);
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
        self.edits.extend(edits);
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
        self.edits.extend(e);
        Ok(Ok(()))
    }
}

/// Largest miss (m) an unrotated constant offset may cause before its motion is not
/// corrected: half the micrometre a corrected length is written with.
pub const OFFSET_TOLERANCE_M: f64 = 0.5e-6;

/// Apply the correction to every motion of `program` in `mode` ([`Scope::All`]); nothing is
/// written, the new file contents are returned (all or nothing). A motion the reader flagged
/// ([`Motion::issues`]) or whose joint target cannot be re-solved is not changed and gets the
/// verdict [`Verdict::NotCorrected`].
///
/// # Errors
/// A Cartesian target in an undefined frame (targets mode), a joint target without a robot,
/// no declared frame (frame mode), a non-finite correction, two uses of a named target
/// needing different numbers.
pub fn correct(program: &Program, mode: Mode, input: CorrectionInput<'_>) -> Result<Corrected> {
    correct_with_reached(program, mode, input, &[])
}

/// [`correct`], with the joints (robot model, SI) with which the robot reaches each motion's
/// corrected end point, by index into [`Program::motions`] (`None` where unknown or not
/// reached), from a check of the corrected program. With them (and the robot), the
/// configuration data of a changed Cartesian target that depend on single joint angles only
/// are recomputed and rewritten (KUKA `T`; ABB `cf1`, `cf4`, `cf6`; Fanuc's turn numbers; see
/// [`crate::config`]); the rest is kept and reported as not re-checked.
///
/// # Errors
/// As [`correct`].
pub fn correct_with_reached(
    program: &Program,
    mode: Mode,
    input: CorrectionInput<'_>,
    reached: &[Option<Vec<f64>>],
) -> Result<Corrected> {
    correct_to_poses(program, mode, input, reached, &[])
}
/// [`correct_with_reached`], with the robot base-frame TCP pose each motion's Cartesian end
/// point is to be written at, by index into [`Program::motions`] (`None`: `C * V` as in
/// [`correct`]). A checked path that differs from `C * V` (a tool turned about its free axis,
/// a regenerated pose) is carried into the program this way: the target becomes
/// `F^-1 * pose` in its frame `F`. Via points and joint targets are corrected by `C` as in
/// [`correct`]. In [`Mode::Frame`] only the frame declarations change, so `poses` must be
/// empty or all `None` there.
///
/// # Errors
/// As [`correct`]; [`ProgramError::InvalidInput`] for a pose given in frame mode or a
/// non-finite pose.
pub fn correct_to_poses(
    program: &Program,
    mode: Mode,
    input: CorrectionInput<'_>,
    reached: &[Option<Vec<f64>>],
    poses: &[Option<Isometry3<f64>>],
) -> Result<Corrected> {
    check_poses(mode, poses)?;
    let options = CorrectionOptions {
        scope: Scope::All,
        work_object: None,
        prefer_given: false,
    };
    run(program, mode, input, &options, reached, poses, true)
}

/// Apply the correction to the motions `options` puts in scope, with one verdict per motion
/// ([`Corrected::motions`]): out-of-scope motions stay byte-identical ([`Verdict::LeftAsIs`]);
/// an in-scope motion that cannot be corrected exactly (flagged by the reader, a frame
/// without a value, a joint target without a robot or that cannot be re-solved, an offset the
/// correction would not turn) keeps its bytes and gets [`Verdict::NotCorrected`] with the
/// reason. `reached` is as for [`correct_with_reached`].
///
/// # Errors
/// No motion uses the named work object, several frames and none named, no declared frame
/// in frame mode, a non-finite correction, conflicting edits of a named target.
pub fn correct_motions(
    program: &Program,
    mode: Mode,
    input: CorrectionInput<'_>,
    options: &CorrectionOptions,
    reached: &[Option<Vec<f64>>],
) -> Result<Corrected> {
    correct_motions_to_poses(program, mode, input, options, reached, &[])
}

/// [`correct_motions`], with the pose each motion's Cartesian end point is to be written at
/// (as for [`correct_to_poses`]; only motions in scope use it).
///
/// # Errors
/// As [`correct_motions`] and [`correct_to_poses`].
pub fn correct_motions_to_poses(
    program: &Program,
    mode: Mode,
    input: CorrectionInput<'_>,
    options: &CorrectionOptions,
    reached: &[Option<Vec<f64>>],
    poses: &[Option<Isometry3<f64>>],
) -> Result<Corrected> {
    check_poses(mode, poses)?;
    run(program, mode, input, options, reached, poses, false)
}

/// The registered work object's frame name as `options` choose it from the program's
/// motions: `None` for the robot base frame (or [`Scope::All`]).
///
/// # Errors
/// As [`correct_motions`]: no motion in the named frame, or several frames and none named.
pub fn registered_work_object(
    program: &Program,
    options: &CorrectionOptions,
) -> Result<Option<String>> {
    Ok(work_object(program, options)?.flatten())
}

/// For each motion of `program`, whether `options` put it in scope (see [`Scope`]): the
/// motions a correction may move. A motion out of scope is left as is.
///
/// # Errors
/// As [`registered_work_object`].
pub fn motions_in_scope(program: &Program, options: &CorrectionOptions) -> Result<Vec<bool>> {
    let wo = work_object(program, options)?;
    Ok(in_scope(program, &wo).iter().map(|r| r.is_ok()).collect())
}

fn check_poses(mode: Mode, poses: &[Option<Isometry3<f64>>]) -> Result<()> {
    for (i, p) in poses.iter().enumerate() {
        let Some(p) = p else { continue };
        if mode == Mode::Frame {
            return Err(ProgramError::InvalidInput {
                field: "--mode".into(),
                reason: "frame mode changes only the frame declarations; a target pose other \
                         than C * V (a turn about the tool axis, a regenerated pose) cannot be \
                         written in it (use targets mode)"
                    .into(),
            });
        }
        check_rigid(&format!("the pose of motion {}", i + 1), p)?;
    }
    Ok(())
}

/// Whether a target the program does not state is the robot's current position (KRL
/// `$AXIS_ACT`/`$POS_ACT`, URScript `get_actual_tcp_pose()`, `get_forward_kin()`,
/// `get_actual_joint_positions()`): a motion to it does not move the robot.
fn is_current_position(text: &str) -> bool {
    let t: String = text
        .chars()
        .filter(|c| !c.is_whitespace())
        .collect::<String>()
        .to_ascii_lowercase();
    [
        "$axis_act",
        "$pos_act",
        "get_actual_tcp_pose()",
        "get_forward_kin()",
        "get_actual_joint_positions()",
    ]
    .contains(&t.as_str())
}

/// The frame name a motion is in, as verdicts print it.
fn frame_label(frame: &Option<FrameRef>) -> String {
    frame
        .as_ref()
        .map_or("base".to_string(), |f| f.name.clone())
}

fn is_cartesian(m: &Motion) -> bool {
    matches!(m.target, Target::Cartesian(_)) || matches!(m.via, Some(Target::Cartesian(_)))
}

fn is_joint_like(m: &Motion) -> bool {
    matches!(m.target, Target::Joints(_))
        || (matches!(m.target, Target::Unknown(_))
            && m.kind == MoveKind::Joint
            && m.frame.is_none()
            && m.issues.is_empty())
}

/// The work object the scope is taken from: `Some(None)` for the robot base frame, `None`
/// for [`Scope::All`].
fn work_object(program: &Program, options: &CorrectionOptions) -> Result<Option<Option<String>>> {
    if options.scope == Scope::All {
        return Ok(None);
    }
    let mut used: Vec<Option<String>> = Vec::new();
    for m in &program.motions {
        if is_joint_like(m) || m.frame_source == FrameSource::Parameter {
            continue;
        }
        let f = m.frame.as_ref().map(|f| f.name.clone());
        if !used.contains(&f) {
            used.push(f);
        }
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
fn in_scope(
    program: &Program,
    wo: &Option<Option<String>>,
) -> Vec<std::result::Result<(), String>> {
    let Some(wo) = wo else {
        return vec![Ok(()); program.motions.len()];
    };
    let matches = |m: &Motion| match (&m.frame, wo) {
        (None, None) => true,
        (Some(f), Some(w)) => f.name.eq_ignore_ascii_case(w),
        _ => false,
    };
    let inside: Vec<usize> = program
        .motions
        .iter()
        .enumerate()
        .filter(|(_, m)| is_cartesian(m) && matches(m))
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
                // Whichever frame each call passes: possibly the work object.
                Ok(())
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

fn run(
    program: &Program,
    mode: Mode,
    input: CorrectionInput<'_>,
    options: &CorrectionOptions,
    reached: &[Option<Vec<f64>>],
    poses: &[Option<Isometry3<f64>>],
    strict: bool,
) -> Result<Corrected> {
    check_rigid("--transform", input.correction)?;
    for (name, f) in input.frames {
        check_rigid(&format!("--frame {name}"), f)?;
    }
    let wo = work_object(program, options)?;
    let scope = in_scope(program, &wo);
    let mut ctx = Ctx {
        program,
        input,
        strict,
        prefer_given: options.prefer_given,
        edits: Vec::new(),
        byte_edits: Vec::new(),
        notes: Vec::new(),
        changed: 0,
    };
    let mut verdicts: Vec<(Verdict, String)> = Vec::with_capacity(program.motions.len());
    match mode {
        Mode::Targets => {
            for (i, m) in program.motions.iter().enumerate() {
                if let Err(why) = &scope[i] {
                    verdicts.push((Verdict::LeftAsIs, why.clone()));
                    continue;
                }
                let at = program.motion_location(m);
                if !m.issues.is_empty() {
                    verdicts.push((Verdict::NotCorrected, m.issues.join("; ")));
                    continue;
                }
                if let Target::Unknown(text) = &m.target
                    && is_current_position(text)
                {
                    verdicts.push((
                        Verdict::LeftAsIs,
                        format!("'{text}' is where the robot already is: nothing to correct"),
                    ));
                    continue;
                }
                if let Some(inc) = &m.increment {
                    let outcome = match increment_start(program, i, &verdicts) {
                        Err(why) => Err(why),
                        Ok(()) => ctx.increment(inc, m, &at)?,
                    };
                    verdicts.push(match outcome {
                        Ok(()) => (Verdict::Corrected, String::new()),
                        Err(why) => (Verdict::NotCorrected, why),
                    });
                    continue;
                }
                if let Target::Unknown(text) = &m.target {
                    ctx.note(
                        at.clone(),
                        format!("target '{text}' is not stated in the program; not corrected"),
                    );
                    verdicts.push((
                        Verdict::NotCorrected,
                        format!(
                            "target '{text}' is not stated in the program (held by the \
                             controller or computed at run time)"
                        ),
                    ));
                    continue;
                }
                // All or nothing per motion: a failed via point undoes its end point.
                let mark = (
                    ctx.edits.len(),
                    ctx.byte_edits.len(),
                    ctx.notes.len(),
                    ctx.changed,
                );
                let mut failed = None;
                for (k, t) in std::iter::once(&m.target).chain(m.via.iter()).enumerate() {
                    // The reached joints belong to the motion's end point, not its via point.
                    let (reached, pose) = if k == 0 {
                        (
                            reached.get(i).and_then(|q| q.as_deref()),
                            poses.get(i).and_then(Option::as_ref),
                        )
                    } else {
                        (None, None)
                    };
                    let outcome = match t {
                        Target::Cartesian(c) => ctx.cartesian(c, m, &at, reached, pose)?,
                        Target::Joints(j) => ctx.joints(j, &at)?,
                        Target::Unknown(text) => {
                            Err(format!("via point '{text}' is not stated in the program"))
                        }
                    };
                    if let Err(why) = outcome {
                        failed = Some(why);
                        break;
                    }
                }
                match failed {
                    None => verdicts.push((Verdict::Corrected, String::new())),
                    Some(why) => {
                        ctx.edits.truncate(mark.0);
                        ctx.byte_edits.truncate(mark.1);
                        ctx.notes.truncate(mark.2);
                        ctx.changed = mark.3;
                        verdicts.push((Verdict::NotCorrected, why));
                    }
                }
            }
        }
        Mode::Frame => {
            frame_mode(&mut ctx, &wo, &scope, &mut verdicts)?;
        }
    }
    shared_targets(program, &ctx.edits, &mut verdicts);
    // A named target used by several motions is corrected once and noted once.
    let mut seen = std::collections::HashSet::new();
    ctx.notes
        .retain(|n| seen.insert((n.file.clone(), n.line, n.message.clone())));
    let bytes = apply_edits(program, &ctx.edits, &ctx.byte_edits)?;
    let files = program
        .files
        .iter()
        .zip(bytes)
        .map(|(f, b)| CorrectedFile {
            file_name: std::path::Path::new(&f.name)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| f.name.clone()),
            bytes: b,
        })
        .collect();
    let motions = program
        .motions
        .iter()
        .zip(verdicts)
        .enumerate()
        .map(|(i, (m, (verdict, reason)))| MotionVerdict {
            motion: i,
            file: program
                .files
                .get(m.file)
                .map(|f| f.name.clone())
                .unwrap_or_default(),
            line: m.line,
            name: m.target_name(),
            frame: frame_label(&m.frame),
            frame_source: m.frame_source.as_str(),
            tool: m.tool.as_ref().map_or("-".to_string(), |t| t.name.clone()),
            kind: m.kind_label(),
            verdict,
            reason: match (&m.condition, reason.is_empty()) {
                (Some(c), true) => format!("conditional: {c}"),
                (Some(c), false) => format!("{reason}; conditional: {c}"),
                (None, _) => reason,
            },
        })
        .collect();
    Ok(Corrected {
        files,
        notes: ctx.notes,
        changed: ctx.changed,
        motions,
        work_object: wo.map(|w| w.unwrap_or_else(|| "base".into())),
    })
}

/// An increment lands on the corrected point only when it starts from one: the motion before
/// it (the robot's position when it starts) must be corrected.
fn increment_start(
    program: &Program,
    i: usize,
    verdicts: &[(Verdict, String)],
) -> std::result::Result<(), String> {
    match (i.checked_sub(1), verdicts.last()) {
        (Some(p), Some((v, _))) => {
            if matches!(v, Verdict::Corrected | Verdict::CorrectedThroughFrame) {
                Ok(())
            } else {
                Err(format!(
                    "the increment starts where the motion before it (line {}) ends, which is \
                     {}: from there it cannot land on the corrected point",
                    program.motions[p].line,
                    v.as_str()
                ))
            }
        }
        _ => Err(
            "the increment starts where the robot is when the program starts, which the \
             correction does not know"
                .into(),
        ),
    }
}

/// A motion that is not corrected (or out of scope) but whose named target is rewritten for
/// another motion moves all the same: its verdict says so.
fn shared_targets(program: &Program, edits: &[NumberEdit], verdicts: &mut [(Verdict, String)]) {
    let edited = |t: &Target| -> bool {
        let fields = match t {
            Target::Cartesian(c) if c.name.is_some() => &c.fields,
            Target::Joints(j) if j.name.is_some() => &j.fields,
            _ => return false,
        };
        fields
            .iter()
            .any(|f| edits.iter().any(|e| e.span == f.span))
    };
    for (m, v) in program.motions.iter().zip(verdicts.iter_mut()) {
        if v.0 == Verdict::Corrected || v.0 == Verdict::CorrectedThroughFrame {
            continue;
        }
        let moved = std::iter::once(&m.target).chain(m.via.iter()).any(edited);
        if moved {
            let name = m.target_name();
            v.1 = format!(
                "{}; but its named target {name} is rewritten for another motion, so this \
                 motion moves with it",
                v.1
            );
            v.0 = Verdict::NotCorrected;
        }
    }
}

fn frame_mode(
    ctx: &mut Ctx<'_>,
    wo: &Option<Option<String>>,
    scope: &[std::result::Result<(), String>],
    verdicts: &mut Vec<(Verdict, String)>,
) -> Result<()> {
    let program = ctx.program;
    let input = ctx.input;
    let mut undeclared: Vec<String> = Vec::new();
    let mut decls: Vec<usize> = Vec::new();
    for (i, m) in program.motions.iter().enumerate() {
        if scope[i].is_err() || !is_cartesian(m) || m.frame_source == FrameSource::Parameter {
            continue;
        }
        match &m.frame {
            Some(FrameRef { decl: Some(d), .. }) => {
                if !decls.contains(d) {
                    decls.push(*d);
                }
            }
            Some(FrameRef { name, decl: None }) => {
                if !undeclared.contains(name) {
                    undeclared.push(name.clone());
                }
            }
            None => {
                let n = "the robot base frame".to_string();
                if !undeclared.contains(&n) {
                    undeclared.push(n);
                }
            }
        }
    }
    let _ = wo;
    if !undeclared.is_empty() || decls.is_empty() {
        let dialect = dialect_by_name(program.dialect)?;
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
        let notation = if known
            || first.as_deref() == Some("the robot base frame")
            || first.is_none()
        {
            dialect.notation(&(input.correction * f))
        } else {
            format!(
                "{} (this is C; the corrected frame is C * {}: give --frame {}=frame.json to print it)",
                dialect.notation(input.correction),
                first.clone().unwrap_or_default(),
                first.unwrap_or_default()
            )
        };
        return Err(ProgramError::NoDeclaredFrame {
            reason: frame_text,
            notation,
        });
    }
    for &i in &decls {
        let d = &program.frames[i];
        let new = input.correction * d.pose;
        let e = pose_edits(program, &d.encoding, &d.fields, &new)?;
        if !e.is_empty() {
            ctx.changed += 1;
        }
        ctx.edits.extend(e);
    }
    for (i, m) in program.motions.iter().enumerate() {
        if let Err(why) = &scope[i] {
            verdicts.push((Verdict::LeftAsIs, why.clone()));
            continue;
        }
        if let Target::Unknown(text) = &m.target
            && is_current_position(text)
        {
            verdicts.push((
                Verdict::LeftAsIs,
                format!("'{text}' is where the robot already is: nothing to correct"),
            ));
            continue;
        }
        if m.increment.is_some() && m.issues.is_empty() {
            // The frame moves and the targets stay: whatever the controller does with an
            // increment in the frame's or the tool's axes (turns included), it does the same
            // in the corrected frame, if the increment starts from a corrected point.
            verdicts.push(match increment_start(program, i, verdicts) {
                Err(why) => (Verdict::NotCorrected, why),
                Ok(()) => (Verdict::CorrectedThroughFrame, String::new()),
            });
            continue;
        }
        if !is_cartesian(m) {
            if matches!(m.target, Target::Joints(_)) {
                let at = program.motion_location(m);
                ctx.note(
                    at,
                    "joint target: not frame-relative, left unchanged in frame mode".into(),
                );
            }
            verdicts.push((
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
            ));
            continue;
        }
        // Only issues that a frame correction does not make right remain.
        if !m.issues.is_empty() {
            verdicts.push((
                Verdict::NotCorrected,
                format!("moves with its frame, but: {}", m.issues.join("; ")),
            ));
            continue;
        }
        verdicts.push((Verdict::CorrectedThroughFrame, String::new()));
    }
    Ok(())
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
    let dialect = dialect_by_name(program.dialect)?;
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
