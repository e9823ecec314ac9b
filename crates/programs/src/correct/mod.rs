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
//! from the target and shared by several (Yaskawa `///RCONF`, [`Configuration::Stated`](crate::model::Configuration::Stated)) is
//! never rewritten; its dialect's [`crate::Dialect::recheck_configuration`] says per target
//! whether the reached joints agree.

mod frame;
mod scope;
mod targets;

use std::collections::HashMap;

use nalgebra::Isometry3;
use robocal_kinematics::Robot;

pub use frame::{GivenPose, SAME_POSE_TOLERANCE, check_given_poses};
use scope::{in_scope, is_cartesian, work_object};

use crate::error::{ProgramError, Result};
use crate::model::{FrameRef, Motion, Program, Target};
use crate::rewrite::{ByteEdit, NumberEdit, PackedEdit, apply_packed_edits};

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

/// The state of one correction: the inputs and the edits, notes and count so far.
struct Ctx<'a> {
    program: &'a Program,
    input: CorrectionInput<'a>,
    /// Missing inputs (an undefined frame, no robot for a joint target) are errors, not
    /// verdicts (the behaviour of [`correct`]).
    strict: bool,
    /// The caller's frames before the program's declarations.
    prefer_given: bool,
    /// The number edits so far, packed (a 100,000-motion program has some 700,000).
    edits: Vec<PackedEdit>,
    byte_edits: Vec<ByteEdit>,
    notes: Vec<Note>,
    changed: usize,
}

impl Ctx<'_> {
    /// Keeps `edits` (packed) for the rewrite at the end.
    ///
    /// # Errors
    /// [`ProgramError::InvalidInput`] for an edit beyond 4 GiB into its file.
    fn add_edits(&mut self, edits: Vec<NumberEdit>) -> Result<()> {
        self.edits.reserve(edits.len());
        for e in &edits {
            let packed = PackedEdit::new(e).ok_or_else(|| ProgramError::InvalidInput {
                field: self.program.span_location(&e.span).to_string(),
                reason: "a number more than 4 GiB into its file cannot be rewritten".into(),
            })?;
            self.edits.push(packed);
        }
        Ok(())
    }
}

/// Largest miss (m) an unrotated constant offset may cause before its motion is not
/// corrected: half the micrometre a corrected length is written with.
pub const OFFSET_TOLERANCE_M: f64 = 0.5e-6;
/// Apply the correction to every motion of `program` in `mode` ([`Scope::All`]); nothing is
/// written, the new file contents are returned (all or nothing). A motion the reader flagged
/// ([`Motion::issues`](crate::model::Motion::issues)) or whose joint target cannot be re-solved is not changed and gets the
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

/// What a correction computes before the per-motion verdicts are listed.
struct Edited {
    /// Every file's new bytes, in [`Program::files`] order.
    bytes: Vec<Vec<u8>>,
    notes: Vec<Note>,
    changed: usize,
    /// Verdict and reason per motion, in [`Program::motions`] order.
    verdicts: Vec<(Verdict, String)>,
    /// As [`Corrected::work_object`].
    work_object: Option<String>,
}

/// The correction of `program` in `mode`, one verdict per motion: the scope, the edits of
/// the motions in it ([`targets::targets_mode`]) or of their frames ([`frame::frame_mode`]),
/// the rewritten files and the verdicts. `strict`: a missing input is an error, not a
/// verdict.
fn run(
    program: &Program,
    mode: Mode,
    input: CorrectionInput<'_>,
    options: &CorrectionOptions,
    reached: &[Option<Vec<f64>>],
    poses: &[Option<Isometry3<f64>>],
    strict: bool,
) -> Result<Corrected> {
    let mut edited = edit(program, mode, input, options, reached, poses, strict)?;
    let verdicts = std::mem::take(&mut edited.verdicts);
    let motions = program
        .motions
        .iter()
        .zip(verdicts)
        .enumerate()
        .map(|(i, (m, v))| motion_verdict(program, i, m, v))
        .collect();
    Ok(corrected(program, edited, motions))
}

/// [`correct`] (`options` `None`) or [`correct_motions`] (`Some(options)`), for a caller that
/// needs the program's motions no more (`robocal program transform`): they are taken out of
/// `program` as their verdicts are listed, so the model and the verdicts are not held
/// together (at 100,000 motions about 110 MB and 30 MB). Afterwards `program.motions` is
/// empty; its files, frames and tools are kept. On an error `program` is unchanged.
///
/// # Errors
/// As [`correct`] or [`correct_motions`].
pub fn correct_taking_motions(
    program: &mut Program,
    mode: Mode,
    input: CorrectionInput<'_>,
    options: Option<&CorrectionOptions>,
) -> Result<Corrected> {
    let all = CorrectionOptions {
        scope: Scope::All,
        work_object: None,
        prefer_given: false,
    };
    let (options, strict) = match options {
        Some(o) => (o, false),
        None => (&all, true),
    };
    let mut edited = edit(program, mode, input, options, &[], &[], strict)?;
    let verdicts = std::mem::take(&mut edited.verdicts);
    let taken = std::mem::take(&mut program.motions);
    let mut motions = Vec::with_capacity(taken.len());
    for (i, (m, v)) in taken.into_iter().zip(verdicts).enumerate() {
        motions.push(motion_verdict(program, i, &m, v));
    }
    Ok(corrected(program, edited, motions))
}

/// The scope, the edits and the new bytes of a correction (see [`run`]), with a verdict and
/// reason per motion.
fn edit(
    program: &Program,
    mode: Mode,
    input: CorrectionInput<'_>,
    options: &CorrectionOptions,
    reached: &[Option<Vec<f64>>],
    poses: &[Option<Isometry3<f64>>],
    strict: bool,
) -> Result<Edited> {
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
        Mode::Targets => targets::targets_mode(&mut ctx, &scope, reached, poses, &mut verdicts)?,
        Mode::Frame => frame::frame_mode(&mut ctx, &wo, &scope, &mut verdicts)?,
    }
    drop(scope);
    shared_targets(program, &ctx.edits, &mut verdicts);
    dedup_notes(&mut ctx.notes);
    let bytes = apply_packed_edits(program, &mut ctx.edits, &mut ctx.byte_edits)?;
    drop((ctx.edits, ctx.byte_edits));
    Ok(Edited {
        bytes,
        notes: ctx.notes,
        changed: ctx.changed,
        verdicts,
        work_object: wo.map(|w| w.unwrap_or_else(|| "base".into())),
    })
}

/// The result of a correction from its edits and its verdicts.
fn corrected(program: &Program, edited: Edited, motions: Vec<MotionVerdict>) -> Corrected {
    let files = program
        .files
        .iter()
        .zip(edited.bytes)
        .map(|(f, b)| CorrectedFile {
            file_name: std::path::Path::new(&f.name)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| f.name.clone()),
            bytes: b,
        })
        .collect();
    Corrected {
        files,
        notes: edited.notes,
        changed: edited.changed,
        motions,
        work_object: edited.work_object,
    }
}

/// Keeps the first of equal notes (a named target used by several motions is corrected once
/// and noted once), comparing them by reference rather than by copies.
fn dedup_notes(notes: &mut Vec<Note>) {
    let keep: Vec<bool> = {
        let mut seen = std::collections::HashSet::with_capacity(notes.len());
        notes
            .iter()
            .map(|n| seen.insert((n.file.as_str(), n.line, n.message.as_str())))
            .collect()
    };
    let mut keep = keep.into_iter();
    notes.retain(|_| keep.next().unwrap_or(true));
}

/// The verdict of motion `i` as [`Corrected::motions`] lists it: with the motion's file,
/// line, name, frame, tool and kind, and its condition (if any) in the reason.
fn motion_verdict(
    program: &Program,
    i: usize,
    m: &Motion,
    (verdict, reason): (Verdict, String),
) -> MotionVerdict {
    MotionVerdict {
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
    }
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
fn shared_targets(program: &Program, edits: &[PackedEdit], verdicts: &mut [(Verdict, String)]) {
    let edited = |t: &Target| -> bool {
        let fields = match t {
            Target::Cartesian(c) if c.name.is_some() => &c.fields,
            Target::Joints(j) if j.name.is_some() => &j.fields,
            _ => return false,
        };
        fields
            .iter()
            .any(|f| edits.iter().any(|e| e.is_at(&f.span)))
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
