//! The robot-program use cases: a program's motions as a path whose waypoints know the
//! motion they come from, its check, and its calibration, in which the program written is the
//! program checked.
//!
//! [`ProgramPath::new`] resolves every motion of a [`Program`] into the robot base frame
//! ([`robocal_programs::base_path`]) and builds the follower's [`Path`] from it directly: a
//! joint motion is a `J` waypoint, a linear motion an `L` waypoint, a circular motion its arc
//! sampled every [`ARC_STEP_M`] (linear pieces tagged `via`, the end point untagged). For every
//! waypoint it keeps the [`MotionRef`] it came from: file, line, the pendant's line number
//! where the dialect prints one (Fanuc `  5:`), and the target's name (`P[9]`, `pHome`, `XP1`).
//!
//! [`calibrate_program`] registers the real work object, moves the program's path onto it,
//! checks it (branch search, free tool axis), writes the corrected program in the
//! [`Mode`] asked for — in targets mode every Cartesian target at the pose that was checked,
//! so a turn about a free tool axis is in the program — then reads the written program back
//! and checks it again, as written, in the same run ([`WrittenCheck`]). A written program whose
//! verdict is worse than the first check's is a disagreement: [`WrittenCheck::agrees`] is
//! false and the caller must not hand the program to the robot.

mod order;

use std::collections::HashMap;

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion};
use robocal_io::{PointPairs, Report};
use robocal_kinematics::Robot;
use robocal_pathregen::{Params, Path, Tag, Waypoint};
use robocal_programs::{
    Arc, Corrected, CorrectionInput, CorrectionOptions, GivenPose, Mode, MoveKind, Note,
    PathMotion, Program, SourceFile, base_path, check_given_poses, correct_motions_to_poses,
    motions_in_scope, parse_program, registered_work_object,
};

use crate::{
    CalibrateOptions, Calibration, Cell, Error, PathCheck, PathFrame, Result, ToolAxis,
    calibrate_with_progress, check_path, report_of_check,
};

mod lines;

pub use lines::{LineVerdict, line_table, line_verdicts, verdicts_json};

/// Arc sampling step of circular motions, m.
pub const ARC_STEP_M: f64 = 0.001;

/// The program motion a waypoint comes from.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MotionRef {
    /// Index into [`Program::motions`].
    pub motion: usize,
    /// File name as given.
    pub file: String,
    /// 1-based line in the file.
    pub line: usize,
    /// The line number the teach pendant shows, where the dialect prints one (Fanuc LS
    /// `  5:`); `None` otherwise.
    pub pendant_line: Option<usize>,
    /// The target's name (`P[9]`, `pHome`, `XP1`); `None` for an inline target.
    pub target: Option<String>,
    /// `joint`, `linear` or `circular`.
    #[serde(rename = "move")]
    pub kind: &'static str,
    /// The target is given in joints (a home, a joint-space via), not as a Cartesian pose.
    pub joint_target: bool,
}

impl MotionRef {
    /// How a report names the motion: `file:line`, the pendant's line and the target's
    /// name where known (`deburr.ls:14 (line 5: P[9])`, `seam.src:24 (XP2)`).
    pub fn label(&self) -> String {
        let mut out = format!("{}:{}", self.file, self.line);
        match (self.pendant_line, &self.target) {
            (Some(p), Some(t)) => out.push_str(&format!(" (line {p}: {t})")),
            (Some(p), None) => out.push_str(&format!(" (line {p})")),
            (None, Some(t)) => out.push_str(&format!(" ({t})")),
            (None, None) => {}
        }
        out
    }
}

/// A program's motions as a path in the robot base frame, each waypoint with its motion.
#[derive(Debug, Clone)]
pub struct ProgramPath {
    /// The path the follower checks, robot base frame.
    pub path: Path,
    /// For every waypoint of [`ProgramPath::path`], its index into [`ProgramPath::motions`].
    pub waypoint_motion: Vec<usize>,
    /// The motions with a stated target, in the order the path follows them.
    pub motions: Vec<MotionRef>,
    /// The same motions resolved into the robot base frame.
    pub path_motions: Vec<PathMotion>,
    /// Remarks (motions to targets the program does not state, or never reached: left out).
    pub notes: Vec<Note>,
    /// The path follows execution order (RAPID: the calls from `main`), not file order.
    pub execution_order: bool,
    /// The motions the entry routine never reaches: not in the path, so not checked.
    pub not_reached: Vec<MotionRef>,
}

fn invalid(at: &PathMotion, reason: &str) -> Error {
    Error::Program(robocal_programs::ProgramError::Correction {
        at: robocal_programs::Location {
            file: at.file.clone(),
            line: at.line,
            column: 1,
        },
        reason: reason.into(),
    })
}

impl ProgramPath {
    /// The path of `program`'s motions in the robot base frame (see the module docs);
    /// `frames` are frames the program uses but does not define (`base_from_frame` by name),
    /// `robot` poses joint targets by FK.
    ///
    /// # Errors
    /// [`Error::Program`] for a target in an undefined frame, a joint target without a robot,
    /// a circular motion without a start or with collinear points, too many arc samples, or
    /// a program without a stated target.
    pub fn new(
        program: &Program,
        frames: &HashMap<String, Isometry3<f64>>,
        robot: Option<&Robot>,
    ) -> Result<ProgramPath> {
        let (path_motions, mut notes) = base_path(program, frames, robot)?;
        let followed = order::followed(program, path_motions, &mut notes);
        let path_motions = followed.motions;
        let mut waypoints = Vec::new();
        let mut waypoint_motion = Vec::new();
        let mut motions = Vec::with_capacity(path_motions.len());
        let mut prev: Option<Isometry3<f64>> = None;
        for (i, m) in path_motions.iter().enumerate() {
            let Some(pose) = m.pose else {
                return Err(invalid(m, "a joint target needs the robot for its pose"));
            };
            motions.push(order::motion_ref(program, m));
            let with_speed = |w: Waypoint| Waypoint {
                speed_m_s: m.speed_m_s,
                ..w
            };
            match m.kind {
                MoveKind::Joint => waypoints.push(with_speed(Waypoint::joint(pose))),
                MoveKind::Linear => waypoints.push(with_speed(Waypoint::linear(pose))),
                MoveKind::Circular => {
                    let (Some(start), Some(via)) = (prev, m.via) else {
                        return Err(invalid(
                            m,
                            "a circular motion needs a start point and a stated via point",
                        ));
                    };
                    let arc = Arc::through(&start, &via, &pose).ok_or_else(|| {
                        invalid(
                            m,
                            "the start, via and end points of the circular motion are collinear",
                        )
                    })?;
                    let n = arc
                        .pieces(ARC_STEP_M)
                        .map_err(|reason| invalid(m, &reason))?;
                    for k in 1..n {
                        waypoints.push(with_speed(
                            Waypoint::linear(arc.at(k as f64 / n as f64)).with_tag(Tag::Via),
                        ));
                        waypoint_motion.push(i);
                    }
                    waypoints.push(with_speed(Waypoint::linear(pose)));
                }
            }
            waypoint_motion.push(i);
            prev = Some(pose);
        }
        if waypoints.is_empty() {
            let file = program.files.first().map_or("", |f| f.name.as_str());
            return Err(Error::Cell {
                source_name: file.to_string(),
                field: "program".into(),
                reason: order::no_motion_reason(&followed.not_reached),
            });
        }
        Ok(ProgramPath {
            path: Path::new(waypoints),
            waypoint_motion,
            motions,
            path_motions,
            notes,
            execution_order: followed.execution_order,
            not_reached: followed.not_reached,
        })
    }

    /// Joint targets as commanded: every joint target's waypoint (its motion's end point) is
    /// to be reached at the program's own joints (model convention), not re-solved by IK; a
    /// joint target that cannot be commanded (not finite, beyond any position, outside the
    /// limits) is noted with the reason (the check then finds it infeasible there).
    pub fn command_joint_targets(&mut self, robot: &Robot) {
        for (w, &i) in self.path.waypoints.iter_mut().zip(&self.waypoint_motion) {
            let Some(motion) = self.path_motions.get(i) else {
                continue;
            };
            if w.tags.contains(&Tag::Via) {
                continue;
            }
            if let Some(q) = &motion.model_joints {
                if let Some(problem) = robocal_programs::joint_target_problem(robot, q) {
                    self.notes.push(Note {
                        file: motion.file.clone(),
                        line: motion.line,
                        message: format!("the joint target cannot be commanded: {problem}"),
                    });
                }
                w.joints = Some(q.clone());
            }
        }
    }

    /// The program's first joint target as the follower reaches it (model convention, SI;
    /// clamped into the limits, see `robocal_pathregen::commanded_joints`): where a program that
    /// starts with a joint move puts the robot. `None` without a joint target.
    ///
    /// # Errors
    /// [`Error::Path`] when the joint target does not have one value per joint.
    pub fn first_joint_target(&self, robot: &Robot) -> Result<Option<Vec<f64>>> {
        match self
            .path_motions
            .iter()
            .find_map(|m| m.model_joints.as_ref())
        {
            Some(q) => {
                let zeros = vec![0.0; q.len()];
                Ok(Some(
                    robocal_pathregen::commanded_joints(robot, q, &zeros)?.0,
                ))
            }
            None => Ok(None),
        }
    }

    /// Frees [`ProgramPath::path_motions`] (about 300 bytes a motion) once the joint targets
    /// are commanded ([`ProgramPath::command_joint_targets`],
    /// [`ProgramPath::first_joint_target`]): the check and its report need only the path,
    /// [`ProgramPath::motions`] and [`ProgramPath::waypoint_motion`]. Afterwards those two
    /// methods find no joint target.
    pub fn release_path_motions(&mut self) {
        self.path_motions = Vec::new();
    }

    /// For every waypoint, the name of its motion ([`MotionRef::label`]); an arc's samples
    /// carry their motion's name.
    pub fn waypoint_labels(&self) -> Vec<String> {
        self.waypoint_motion
            .iter()
            .map(|&m| self.motions[m].label())
            .collect()
    }

    /// For every motion of [`ProgramPath::motions`], the index of the waypoint at its end.
    pub fn end_waypoints(&self) -> Vec<usize> {
        let mut out = vec![0; self.motions.len()];
        for (w, &m) in self.waypoint_motion.iter().enumerate() {
            out[m] = w;
        }
        out
    }
}

/// The outcome of [`check_program`].
#[derive(Debug, Clone)]
pub struct ProgramCheck {
    /// The check (branch search and tool-axis section).
    pub check: PathCheck,
    /// `report.json` without `program_lines` (see [`ProgramCheck::to_json`]).
    pub report: Report,
    /// One verdict per motion.
    pub lines: Vec<LineVerdict>,
}

/// `report.json` of a program check: the report's fields and `program_lines`.
#[derive(serde::Serialize)]
struct ProgramReportJson<'a> {
    #[serde(flatten)]
    report: &'a Report,
    program_lines: &'a [LineVerdict],
}

impl ProgramCheck {
    /// `report.json` of the check: [`ProgramCheck::report`] with `program_lines`, one entry per
    /// motion. Written straight from the verdicts, with no JSON tree in memory (a tree of
    /// 100,000 lines takes about 200 MB).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&ProgramReportJson {
            report: &self.report,
            program_lines: &self.lines,
        })
        .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }
}

/// How a program is checked: the parameters (with the step rule, [`Params::rule`]) and the
/// start.
pub struct CheckSetup<'a> {
    /// The robot, tool applied.
    pub robot: &'a Robot,
    /// Check and regeneration parameters.
    pub params: &'a Params,
    /// Where the robot is when the program starts (SI), if known.
    pub start: Option<&'a [f64]>,
    /// Allow another IK branch at the start (see [`crate::check_path`]).
    pub allow_branch_change: bool,
    /// The tool-axis treatment.
    pub tool_axis: ToolAxis,
}

/// Checks `path` (a program's motions, robot base frame) as `setup` says and reports per
/// program line; what `robocal check --program` runs.
///
/// # Errors
/// As [`check_path`].
pub fn check_program(
    path: &ProgramPath,
    setup: &CheckSetup<'_>,
    progress: &dyn robocal_progress::Progress,
) -> Result<ProgramCheck> {
    let check = check_path(
        setup.robot,
        &path.path,
        setup.start,
        setup.params,
        setup.allow_branch_change,
        &setup.tool_axis,
        progress,
    )?;
    let mut report = report_of_check(&check, setup.robot, setup.start);
    order::state_order(&mut report, path);
    let lines = line_verdicts(&report, &check.search.chosen, path);
    Ok(ProgramCheck {
        check,
        report,
        lines,
    })
}

/// The three verdict classes, best first: what exit codes 0, 3 and 1 say.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum VerdictClass {
    /// Feasible (as programmed, or with the tool turned about its free axis).
    Feasible,
    /// Not feasible as programmed, regenerated within the allowed deviation.
    Regenerated,
    /// Infeasible.
    Infeasible,
}

impl VerdictClass {
    /// The class of a report's verdict.
    pub fn of(report: &Report) -> VerdictClass {
        if report.feasible {
            VerdictClass::Feasible
        } else if report.within_max_deviation {
            VerdictClass::Regenerated
        } else {
            VerdictClass::Infeasible
        }
    }

    /// `feasible`, `regenerated`, `infeasible`.
    pub fn as_str(self) -> &'static str {
        match self {
            VerdictClass::Feasible => "feasible",
            VerdictClass::Regenerated => "regenerated",
            VerdictClass::Infeasible => "infeasible",
        }
    }
}

/// The second check of a calibration: the written program, read back and checked as written.
#[derive(Debug, Clone)]
pub struct WrittenCheck {
    /// The written program's path (real cell, robot base frame).
    pub path: ProgramPath,
    /// Its check, the tool axis held as written.
    pub check: ProgramCheck,
    /// The verdict class of the first check (what the written program must reach).
    pub expected: VerdictClass,
    /// The verdict class of the written program.
    pub verdict: VerdictClass,
    /// The written program is at least as good as the first check said
    /// (`verdict <= expected`); when false the program must not be run.
    pub agrees: bool,
}

impl WrittenCheck {
    /// The first motion of the written program that is not feasible, if any.
    pub fn first_problem(&self) -> Option<&LineVerdict> {
        self.check.lines.iter().find(|l| !l.feasible)
    }
}

/// How far the calibration moved the program's motions, split by what they are.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Moved {
    /// Cartesian targets (the work object's): how many, smallest and largest move, m.
    pub cartesian_count: usize,
    /// Smallest move of a Cartesian target, m.
    pub cartesian_min_m: f64,
    /// Largest move of a Cartesian target, m.
    pub cartesian_max_m: f64,
    /// Joint targets (homes, joint-space points): how many.
    pub joint_count: usize,
    /// Largest move of a joint target's TCP, m.
    pub joint_max_m: f64,
}

impl Moved {
    /// The summary line: `moved the work object's 8 targets by 4.6 to 9.3 mm; 2 joint targets
    /// (homes) by up to 18.5 mm`.
    pub fn summary(&self) -> String {
        let mut out = if self.cartesian_count > 0 {
            format!(
                "Calibration moved the program's {} Cartesian target(s) (the work object's) by \
                 {:.2} to {:.2} mm",
                self.cartesian_count,
                self.cartesian_min_m * 1e3,
                self.cartesian_max_m * 1e3
            )
        } else {
            "Calibration moved no Cartesian target".to_string()
        };
        if self.joint_count > 0 {
            out.push_str(&format!(
                "; its {} joint target(s) (homes, joint-space points) by up to {:.2} mm at the TCP",
                self.joint_count,
                self.joint_max_m * 1e3
            ));
        }
        out.push_str(" (real vs CAD work object).");
        out
    }
}

/// The result of [`calibrate_program`].
#[derive(Debug, Clone)]
pub struct ProgramCalibration {
    /// The registration, the correction and the first check (of the program moved onto the
    /// real object); its `report` has `program_lines`, `moved` and `written_program`.
    pub calibration: Calibration,
    /// The program's path in the CAD cell (robot base frame).
    pub cad_path: ProgramPath,
    /// The first check's verdicts per motion.
    pub lines: Vec<LineVerdict>,
    /// The corrected program's files and notes.
    pub corrected: Corrected,
    /// The correction mode used.
    pub mode: Mode,
    /// The written program read back and checked.
    pub written: WrittenCheck,
    /// How far the motions moved.
    pub moved: Moved,
    /// For every motion of [`Corrected::motions`] that was corrected (directly or through
    /// its frame), the error bar of its corrected end point (its waypoint's in the
    /// calibration's assessment); `None` for a motion not corrected, or without bounds.
    pub motion_bounds: Vec<Option<robocal_registration::TargetBound>>,
}

impl ProgramCalibration {
    /// The correction verdicts of `report.json` `program` (work object, counts, `motions`),
    /// every corrected motion with `uncertainty_95_m`, `uncertainty_95_rad` (SI) and
    /// `extrapolated`.
    pub fn verdicts_json(&self) -> serde_json::Value {
        let mut doc = verdicts_json(&self.corrected);
        if let Some(motions) = doc["motions"].as_array_mut() {
            for (m, b) in motions.iter_mut().zip(&self.motion_bounds) {
                if let (Some(b), Some(map)) = (b, m.as_object_mut()) {
                    map.insert("uncertainty_95_m".into(), b.position_95_m.into());
                    map.insert("uncertainty_95_rad".into(), b.rotation_95_rad.into());
                    map.insert("extrapolated".into(), b.extrapolated.into());
                }
            }
        }
        doc
    }
}

/// The error bar of every corrected motion's end point (see
/// [`ProgramCalibration::motion_bounds`]).
fn motion_bounds(
    corrected: &Corrected,
    path: &ProgramPath,
    assessment: &crate::uncertainty::Assessment,
) -> Vec<Option<robocal_registration::TargetBound>> {
    let ends = path.end_waypoints();
    let bounds = assessment.uncertainty.as_ref().map(|u| &u.waypoints);
    corrected
        .motions
        .iter()
        .map(|m| {
            use robocal_programs::Verdict;
            if !matches!(
                m.verdict,
                Verdict::Corrected | Verdict::CorrectedThroughFrame
            ) {
                return None;
            }
            let k = path.motions.iter().position(|r| r.motion == m.motion)?;
            bounds?.get(*ends.get(k)?).copied()
        })
        .collect()
}

/// The program-specific inputs of [`calibrate_program`].
#[derive(Debug, Clone, Copy)]
pub struct ProgramInput<'a> {
    /// The parsed program (its motions in the CAD cell).
    pub program: &'a Program,
    /// Frames the program uses but does not define (`base_from_frame` by name).
    pub frames: &'a HashMap<String, Isometry3<f64>>,
    /// How the correction is written.
    pub mode: Mode,
    /// Which motions move (by default only the registered work object's: homes and other
    /// frames stay byte-identical) and the work object's name in the program.
    pub correction: &'a CorrectionOptions,
    /// Where the cell's tool comes from (`the cell's tool`, `--tool`), or `None` when no tool
    /// was given: the program's own tool (one declared tool used by its motions) is then the
    /// tool the program is checked with.
    pub tool_from: Option<&'a str>,
}

/// The program's own frame and tool are the truth for the program: the cell's work object
/// must equal the program's declaration of the registered work-object frame, and a given tool
/// the program's one declared tool; with no tool given, the program's tool is used. Returns
/// the cell to check with and the frames (the cell's work object standing in for a
/// work-object frame the program names but gives no value).
fn program_cell(
    cell: &Cell,
    input: &ProgramInput<'_>,
) -> Result<(Cell, HashMap<String, Isometry3<f64>>)> {
    let program = input.program;
    let wo = registered_work_object(program, input.correction)?;
    let mut frames = input.frames.clone();
    let mut cell = cell.clone();
    if let Some(name) = &wo {
        let declared = program
            .motions
            .iter()
            .filter_map(|m| m.frame.as_ref())
            .any(|f| f.name.eq_ignore_ascii_case(name) && f.decl.is_some())
            || program
                .frames
                .iter()
                .any(|f| f.name.eq_ignore_ascii_case(name));
        if !declared && !frames.keys().any(|k| k.eq_ignore_ascii_case(name)) {
            frames.insert(name.clone(), cell.base_from_virtual);
        }
    }
    let (tool, mut given) = (*cell.robot.tool(), Vec::new());
    match input.tool_from {
        Some(from) => given.push(GivenPose {
            name: None,
            pose: &tool,
            from,
        }),
        // No tool given: the program's own tool, if it declares one, is the tool.
        None => {
            if let Some(t) = program_tool(program) {
                cell.robot = cell.robot.clone().with_tool(t)?;
            }
        }
    }
    if let Some(name) = &wo {
        given.push(GivenPose {
            name: Some(name),
            pose: &cell.base_from_virtual,
            from: "the cell's base_from_object",
        });
    }
    check_given_poses(program, &given)?;
    Ok((cell, frames))
}

/// The one declared tool the program's motions use (`flange_from_tcp`), if any.
fn program_tool(program: &Program) -> Option<Isometry3<f64>> {
    let mut used = program
        .motions
        .iter()
        .filter_map(|m| m.tool.as_ref())
        .filter_map(|t| t.decl);
    let first = used.next()?;
    used.all(|d| d == first)
        .then(|| program.tools.get(first).map(|d| d.pose))
        .flatten()
}

/// Per waypoint of the program's path, whether its motion stays where the program has it:
/// out of the correction's scope, or flagged by the reader (such a motion keeps its bytes).
fn unmoved_waypoints(
    program: &Program,
    path: &ProgramPath,
    correction: &CorrectionOptions,
) -> Result<Vec<bool>> {
    let in_scope = motions_in_scope(program, correction)?;
    Ok(path
        .waypoint_motion
        .iter()
        .map(|&k| {
            let i = path.motions[k].motion;
            !in_scope[i] || !program.motions[i].issues.is_empty()
        })
        .collect())
}

/// The calibration's base-frame correction as a rigid transform: an affine or similarity fit
/// cannot be written into a program.
fn rigid_correction(program: &Program, cal: &Calibration) -> Result<Isometry3<f64>> {
    rigid(&cal.base_correction.to_matrix4()).ok_or_else(|| Error::Cell {
        source_name: program
            .files
            .first()
            .map_or(String::new(), |f| f.name.clone()),
        field: "registration.method".into(),
        reason: format!(
            "the {} fit gives a correction that is not rigid; a program can only be corrected \
             by a rigid one (use method = \"rigid\")",
            cal.registration.method
        ),
    })
}

/// A rigid transform from a 4x4 matrix whose 3x3 part is a rotation to 1e-6.
fn rigid(m: &nalgebra::Matrix4<f64>) -> Option<Isometry3<f64>> {
    let rot: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    let err = (rot.transpose() * rot - Matrix3::identity()).abs().max();
    if err.is_nan() || err > 1e-6 || rot.determinant() <= 0.0 {
        return None;
    }
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&rot));
    Some(Isometry3::from_parts(
        Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
        q,
    ))
}

/// Calibrates a robot program: registers the real work object from `pairs`, moves the
/// program (robot base frame of the CAD cell) onto it, checks it as `options` say, corrects
/// the program in `input.mode` (targets mode: every Cartesian end point at the pose checked,
/// so a turn about a free tool axis is written; the configuration data recomputed from the
/// joints that reach it), reads the corrected program back and checks it again as written
/// (the tool axis held), and reports both (`report.json` `program_lines`, `written_program`,
/// `moved`). `progress` gets the steps of both checks.
///
/// # Errors
/// As [`calibrate_with_progress`]; [`Error::Program`] for a program that cannot be corrected
/// (undefined frame, frame mode without declared frames, a named target that would need two
/// different values) or whose written form cannot be read back; [`Error::TurnNotWritable`]
/// when the check turned the tool about its free axis and the program cannot carry the turn
/// (frame mode, a named target used with two different turns);
/// [`Error::RegeneratedNotWritable`] likewise for regenerated poses; [`Error::Cell`] for a correction that is not rigid (an affine or similarity
/// fit cannot be written into a program).
pub fn calibrate_program(
    cell: &Cell,
    pairs: &PointPairs,
    input: ProgramInput<'_>,
    options: &CalibrateOptions,
    progress: &dyn robocal_progress::Progress,
) -> Result<ProgramCalibration> {
    let program = input.program;
    let (cell, frames) = program_cell(cell, &input)?;
    let cell = &cell;
    let cad_path = ProgramPath::new(program, &frames, Some(&cell.robot))?;
    // The motions are in the robot base frame of the CAD cell; in the CAD work object's frame
    // they are placed by base_from_real.
    let object_path = cad_path.path.transformed(&cell.base_from_virtual.inverse());
    let options = CalibrateOptions {
        path_frame: Some(PathFrame::Object),
        unmoved_waypoints: unmoved_waypoints(program, &cad_path, input.correction)?,
        ..options.clone()
    };
    let mut cal = calibrate_with_progress(cell, pairs, &object_path, &options, progress)?;
    let c = rigid_correction(program, &cal)?;
    let ends = cad_path.end_waypoints();
    let turned = cal.tool_axis.rotated();
    let written_poses = WrittenPoses::of(&cal, &cad_path, &ends, program.motions.len());
    let correction_input = CorrectionInput {
        correction: &c,
        frames: &frames,
        robot: Some(&cell.robot),
    };
    let corrected = order::stated(
        written_poses.correct(program, &input, correction_input, turned)?,
        &mut cal.report,
        &cad_path,
    );
    let lines = line_verdicts(&cal.report, &cal.search.chosen, &cad_path);
    let moved = moved(&cad_path, &cal.waypoint_correction_m, &ends);
    let start = options
        .start_joints
        .as_deref()
        .or(cell.start_joints.as_deref());
    let written = check_written(
        cell,
        &corrected,
        program,
        &frames,
        &options,
        start,
        &cal.report,
        progress,
    )?;
    let report = &mut cal.report;
    report.extra.insert(
        "program_lines".into(),
        serde_json::to_value(&lines).unwrap_or_default(),
    );
    report.extra.insert(
        "moved".into(),
        serde_json::to_value(moved).unwrap_or_default(),
    );
    report.extra.insert(
        "written_program".into(),
        written_program_json(&corrected, input.mode, turned, &written_poses, &written),
    );
    let motion_bounds = motion_bounds(&corrected, &cad_path, &cal.assessment);
    Ok(ProgramCalibration {
        calibration: cal,
        cad_path,
        lines,
        corrected,
        mode: input.mode,
        written,
        moved,
        motion_bounds,
    })
}

/// What the corrected program is written with, per motion of the program (indexed like
/// [`Program::motions`]).
struct WrittenPoses {
    /// The joints with which the check reaches the motion's end point (feasible ones only).
    reached: Vec<Option<Vec<f64>>>,
    /// The pose written where it differs from `C * V`: the pose checked when the tool was
    /// turned, the pose reached where the path was regenerated (the regenerated joints reach
    /// it exactly, so its configuration data come from them too).
    poses: Vec<Option<Isometry3<f64>>>,
    /// The labels of the targets written at a pose the regeneration reached, each once.
    regenerated_targets: Vec<String>,
}

impl WrittenPoses {
    /// The joints and poses of the calibration's check at the end point of every motion of
    /// `cad_path` (`ends`: their waypoints); `n` is the program's number of motions.
    fn of(cal: &Calibration, cad_path: &ProgramPath, ends: &[usize], n: usize) -> WrittenPoses {
        let regen = &cal.search.chosen;
        let verdict = regen.verdict();
        let mut reached: Vec<Option<Vec<f64>>> = vec![None; n];
        let mut poses: Vec<Option<Isometry3<f64>>> = vec![None; n];
        let turned = cal.tool_axis.rotated();
        let regenerated = !verdict.feasible && verdict.within_max_deviation;
        let mut regenerated_targets: Vec<String> = Vec::new();
        for (m, &w) in cad_path.motions.iter().zip(ends) {
            let Some(&k) = regen.waypoint_samples.get(w) else {
                continue;
            };
            let Some(sample) = regen.samples.get(k) else {
                continue;
            };
            let moved_by_regeneration = regenerated && !m.joint_target && !sample.converged;
            if verdict.waypoints.get(w).is_some_and(|v| v.feasible) || moved_by_regeneration {
                reached[m.motion] = Some(regen.sample_joints(k).to_vec());
            }
            if moved_by_regeneration {
                poses[m.motion] = Some(sample.achieved);
                let label = m.label();
                if !regenerated_targets.contains(&label) {
                    regenerated_targets.push(label);
                }
            } else if turned && !m.joint_target {
                poses[m.motion] = Some(sample.desired);
            }
        }
        WrittenPoses {
            reached,
            poses,
            regenerated_targets,
        }
    }

    /// Corrects the program with these joints and poses; a correction that cannot be
    /// written is [`Error::RegeneratedNotWritable`] when regenerated poses were to be
    /// written, [`Error::TurnNotWritable`] when the tool was `turned` about its free axis.
    fn correct(
        &self,
        program: &Program,
        input: &ProgramInput<'_>,
        correction_input: CorrectionInput<'_>,
        turned: bool,
    ) -> Result<Corrected> {
        match correct_motions_to_poses(
            program,
            input.mode,
            correction_input,
            input.correction,
            &self.reached,
            &self.poses,
        ) {
            Ok(c) => Ok(c),
            Err(e) if !self.regenerated_targets.is_empty() => Err(Error::RegeneratedNotWritable {
                targets: self.regenerated_targets.join(", "),
                reason: e.to_string(),
            }),
            Err(e) if turned => Err(Error::TurnNotWritable {
                reason: e.to_string(),
            }),
            Err(e) => Err(e.into()),
        }
    }
}

/// `report.json` `written_program`: the files written, how, and the second check's verdict.
fn written_program_json(
    corrected: &Corrected,
    mode: Mode,
    turned: bool,
    written_poses: &WrittenPoses,
    written: &WrittenCheck,
) -> serde_json::Value {
    let files: Vec<&str> = corrected
        .files
        .iter()
        .map(|f| f.file_name.as_str())
        .collect();
    serde_json::json!({
        "files": files,
        "mode": mode.as_str(),
        "targets_changed": corrected.changed,
        "tool_axis_turn_written": turned,
        "regenerated_targets_written": written_poses.regenerated_targets,
        "checked_again": true,
        "expected": written.expected,
        "verdict": written.verdict,
        "agrees": written.agrees,
        "feasible": written.check.report.feasible,
        "within_max_deviation": written.check.report.within_max_deviation,
        "max_position_deviation_m": written.check.report.max_position_deviation_m,
        "program_lines": written.check.lines,
    })
}

/// How far each motion's end point moved, split into Cartesian and joint targets.
fn moved(path: &ProgramPath, correction_m: &[f64], ends: &[usize]) -> Moved {
    let mut out = Moved {
        cartesian_min_m: f64::INFINITY,
        ..Moved::default()
    };
    for (m, &w) in path.motions.iter().zip(ends) {
        let d = correction_m.get(w).copied().unwrap_or(0.0);
        if m.joint_target {
            out.joint_count += 1;
            out.joint_max_m = out.joint_max_m.max(d);
        } else {
            out.cartesian_count += 1;
            out.cartesian_min_m = out.cartesian_min_m.min(d);
            out.cartesian_max_m = out.cartesian_max_m.max(d);
        }
    }
    if out.cartesian_count == 0 {
        out.cartesian_min_m = 0.0;
    }
    out
}

/// Reads the corrected files back with the program's dialect and checks them as written.
#[allow(clippy::too_many_arguments)]
fn check_written(
    cell: &Cell,
    corrected: &Corrected,
    program: &Program,
    frames: &HashMap<String, Isometry3<f64>>,
    options: &CalibrateOptions,
    start: Option<&[f64]>,
    first: &Report,
    progress: &dyn robocal_progress::Progress,
) -> Result<WrittenCheck> {
    let files = corrected
        .files
        .iter()
        .map(|f| SourceFile::new(f.file_name.clone(), f.bytes.clone()))
        .collect();
    let written = parse_program(program.dialect.name(), files)?;
    let path = ProgramPath::new(&written, frames, Some(&cell.robot))?;
    let setup = CheckSetup {
        robot: &cell.robot,
        params: &options.params,
        start,
        allow_branch_change: options.allow_branch_change,
        // The turn, if any, is in the written targets now: the program is checked as written.
        tool_axis: ToolAxis {
            free: false,
            params: options.tool_axis,
        },
    };
    let check = check_program(&path, &setup, progress)?;
    let expected = VerdictClass::of(first);
    let verdict = VerdictClass::of(&check.report);
    Ok(WrittenCheck {
        path,
        check,
        expected,
        verdict,
        agrees: verdict <= expected,
    })
}
