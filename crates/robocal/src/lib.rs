#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

use nalgebra::Isometry3;
pub use robocal_io::PathFrame;
use robocal_io::{CellSpec, PointPairs, Report};
use robocal_kinematics::{JointKind, Robot};
use robocal_pathregen::{
    BranchSearch, Params, Path, Regeneration, ToolAxisParams, ToolAxisRotation, ToolAxisSearch,
    Waypoint, search_tool_axis,
};
use robocal_registration::{
    AffineTransform, Base, FitOptions, Method, Real, Registration, Virtual, register,
    transform_path,
};

pub use nalgebra;
pub use robocal_ik as ik;
pub use robocal_io as io;
pub use robocal_kinematics as kinematics;
pub use robocal_pathregen as pathregen;
pub use robocal_programs as programs;
pub use robocal_progress as progress;
pub use robocal_registration as registration;

pub mod cellfile;
pub mod program;
pub mod tcp;
pub mod tiplink;
pub mod uncertainty;
pub use cellfile::{CellOverrides, LoadedCell, Subject, load_cell};
pub use program::{
    LineVerdict, MotionRef, ProgramCalibration, ProgramCheck, ProgramInput, ProgramPath,
    VerdictClass, WrittenCheck, calibrate_program, check_program,
};

/// The types and functions most programs need.
pub mod prelude {
    pub use robocal_ik::{
        Dls, GlobalConfig, GlobalSolver, IkConfig, IkSolution, IkSolver, IterativeSolver, StepRule,
        WeightedDls,
    };
    pub use robocal_io::{CellSpec, CsvOptions, OutputSet, PointPairs, Report};
    pub use robocal_kinematics::{Robot, builtin, resolve_robot};
    pub use robocal_pathregen::{
        MoveType, Params, Path, Regeneration, Tag, Verdict, Waypoint, follow_path,
    };
    pub use robocal_registration::{
        AffineTransform, Base, Method, Object, Real, Transform, Virtual, register,
    };
}

/// The one error type of the facade.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A cell, pairs or path problem of the I/O layer.
    #[error(transparent)]
    Io(#[from] robocal_io::IoError),
    /// Registration failed (too few, degenerate or non-finite point pairs).
    #[error("registering the work object: {0}")]
    Registration(#[from] robocal_registration::RegistrationError),
    /// The check or regeneration failed (bad start joints, parameters, model).
    #[error(transparent)]
    Path(#[from] robocal_pathregen::PathError),
    /// A robot model error.
    #[error(transparent)]
    Kinematics(#[from] robocal_kinematics::KinematicsError),
    /// A robot program that cannot be read, resolved or corrected.
    #[error(transparent)]
    Program(#[from] robocal_programs::ProgramError),
    /// The check turned the tool about its free axis, and the corrected program cannot say so
    /// (frame mode, or a named target used by motions that need different turns): the
    /// program that would be written is not the one checked.
    #[error(
        "the check made the path feasible by turning the tool about its free axis, but the \
         corrected program cannot carry the turn: {reason}"
    )]
    TurnNotWritable {
        /// Why (the program error).
        reason: String,
    },
    /// The check regenerated the path within the allowed deviation and reached some targets
    /// only at other poses, and the corrected program cannot carry those poses (frame mode,
    /// or a named target used by motions regenerated to different poses): the program that
    /// would be written is not the one checked.
    #[error(
        "the check regenerated the path and reached {targets} only at other poses, but the \
         corrected program cannot carry them: {reason}"
    )]
    RegeneratedNotWritable {
        /// The targets regenerated (program line and name, comma-separated).
        targets: String,
        /// Why (the program error).
        reason: String,
    },
    /// Tool-calibration poses that cannot determine the TCP, or cannot be turned into flange
    /// poses.
    #[error("{source_name}: {}{reason}", tcp::location(*line, *role))]
    ToolCalibration {
        /// The poses file as named.
        source_name: String,
        /// The 1-based line of the pose at fault, when one is.
        line: Option<usize>,
        /// That pose's role, when the reason is about it.
        role: Option<robocal_registration::TcpRole>,
        /// What is wrong, and which pose to add or fix.
        reason: String,
    },
    /// A value of the cell that does not fit the robot.
    #[error("{source_name}: {field}: {reason}")]
    Cell {
        /// The cell file (or `<cell>`).
        source_name: String,
        /// The field (`start_joints`, `registration.method`).
        field: String,
        /// What is wrong.
        reason: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A cell ready to calibrate: the robot (with its tool), the CAD work object, optional start
/// joints (SI) and the registration method.
#[derive(Debug, Clone)]
pub struct Cell {
    /// The robot, tool applied.
    pub robot: Robot,
    /// The virtual (CAD) work object in the robot base frame.
    pub base_from_virtual: Isometry3<f64>,
    /// Where the robot is when the program starts, SI (rad, m), if known.
    pub start_joints: Option<Vec<f64>>,
    /// How to fit the real work object.
    pub method: Method,
    /// The frame of the path's poses (default: the robot base frame).
    pub path_frame: PathFrame,
    /// The tool is symmetric about its z axis (`tool_axis_free` in the cell file; default
    /// false): [`calibrate`] may turn it about that axis where the path is not feasible as
    /// programmed (see [`check_path`]).
    pub tool_axis_free: bool,
    /// The noise of each measured coordinate, m (`[registration] measurement_sigma_mm`):
    /// the sigma of the uncertainty bounds; `None`: estimated from the residuals.
    pub measurement_sigma_m: Option<f64>,
    /// The tool calibration of the cell's `[tcp]` section, when it has one (set by
    /// [`load_cell`], whose resolved tool `robot` carries); [`calibrate`] reports it in
    /// `report.json` `tcp`.
    pub tool_calibration: Option<tcp::CellTool>,
    /// Warnings about the robot model and tool for plausible mistakes (a chain ending at
    /// `flange` beside `tool0`, see [`tiplink`]), found by [`load_cell`]; [`calibrate`] puts
    /// them first among its warnings.
    pub model_warnings: Vec<String>,
}

impl Cell {
    /// The cell's own warnings, in the order a run states them: the robot model's
    /// ([`Cell::model_warnings`]), then the tool calibration's (its fit, then a stated tool
    /// beyond its bound).
    pub fn warnings(&self) -> Vec<String> {
        let mut out = self.model_warnings.clone();
        if let Some(t) = &self.tool_calibration {
            out.extend(t.all_warnings());
        }
        out
    }

    /// A cell with a rigid fit and no start joints.
    pub fn new(robot: Robot, base_from_virtual: Isometry3<f64>) -> Cell {
        Cell {
            robot,
            base_from_virtual,
            start_joints: None,
            method: Method::Rigid,
            path_frame: PathFrame::Base,
            tool_axis_free: false,
            measurement_sigma_m: None,
            tool_calibration: None,
            model_warnings: Vec::new(),
        }
    }

    /// The cell a parsed cell file describes, on `robot` (the model the file names, resolved
    /// by the caller); applies the file's stated `tool` and converts its start joints to SI.
    /// A `[tcp]` section is not read here (it names a file): [`load_cell`] calibrates it and
    /// replaces the tool.
    ///
    /// # Errors
    /// [`Error::Cell`] for a start-joint count that does not fit the robot or an unknown
    /// registration method; [`Error::Kinematics`] for a bad tool.
    pub fn from_spec(spec: &CellSpec, robot: Robot, source: &str) -> Result<Cell> {
        let mut robot = robot.with_tool(spec.tool.unwrap_or_else(Isometry3::identity))?;
        if let Some(base_from_model) = spec.base_from_model {
            let world_from_base = base_from_model * robot.base();
            robot = robot.with_base(world_from_base)?;
        }
        if let Some(joints) = &spec.controller_joints {
            let map = controller_map(spec, joints, &robot, source)?;
            robot = robot.with_controller_map(map)?;
        }
        let start_joints = match &spec.start_joints {
            None => None,
            Some(q) => {
                if q.len() != robot.n_joints() {
                    return Err(Error::Cell {
                        source_name: source.to_string(),
                        field: "start_joints".into(),
                        reason: format!(
                            "{} values, the robot has {} joints",
                            q.len(),
                            robot.n_joints()
                        ),
                    });
                }
                let a = spec.angle_unit.to_si_factor();
                let l = spec.length_unit.to_si_factor();
                Some(
                    robot
                        .joints()
                        .iter()
                        .zip(q)
                        .map(|(j, v)| match j.kind {
                            JointKind::Revolute => v * a,
                            JointKind::Prismatic => v * l,
                        })
                        .collect(),
                )
            }
        };
        let method: Method = spec.registration_method;
        Ok(Cell {
            robot,
            base_from_virtual: spec.base_from_object,
            start_joints,
            method,
            path_frame: spec.path_frame,
            tool_axis_free: spec.tool_axis_free,
            measurement_sigma_m: spec.measurement_sigma_m,
            tool_calibration: None,
            model_warnings: Vec::new(),
        })
    }
}

/// The cell's `[[controller_joints]]` as the robot's controller map (offsets in SI, couplings
/// by joint index).
fn controller_map(
    spec: &CellSpec,
    joints: &[robocal_io::ControllerJointSpec],
    robot: &Robot,
    source: &str,
) -> Result<Vec<robocal_kinematics::ControllerJoint>> {
    let cell_error = |field: String, reason: String| Error::Cell {
        source_name: source.to_string(),
        field,
        reason,
    };
    if joints.len() != robot.n_joints() {
        return Err(cell_error(
            "controller_joints".into(),
            format!(
                "{} entries, the robot has {} joints (one entry per joint, in chain order)",
                joints.len(),
                robot.n_joints()
            ),
        ));
    }
    let names: Vec<&str> = robot.joints().iter().map(|j| j.name.as_str()).collect();
    robot
        .joints()
        .iter()
        .zip(joints)
        .enumerate()
        .map(|(i, (joint, c))| {
            let unit = match joint.kind {
                JointKind::Revolute => spec.angle_unit.to_si_factor(),
                JointKind::Prismatic => spec.length_unit.to_si_factor(),
            };
            let coupling = match &c.coupling {
                None => None,
                Some((name, factor)) => {
                    let j = names.iter().position(|n| n == name).ok_or_else(|| {
                        cell_error(
                            format!("controller_joints[{i}].coupling.joint"),
                            format!("no joint named '{name}' (joints: {})", names.join(", ")),
                        )
                    })?;
                    Some((j, *factor))
                }
            };
            Ok(robocal_kinematics::ControllerJoint {
                sign: c.sign,
                offset: c.offset * unit,
                coupling,
            })
        })
        .collect()
}

/// How to calibrate.
#[derive(Debug, Clone, Default)]
pub struct CalibrateOptions {
    /// Check and regeneration parameters.
    pub params: Params,
    /// Start joints (SI); override the cell's.
    pub start_joints: Option<Vec<f64>>,
    /// With start joints: allow starting on another IK branch of the first waypoint when the
    /// path from the given joints is infeasible or beyond the allowed deviation (default
    /// false: the given joints are where the robot is, and are kept). Without start joints a
    /// branch is always chosen.
    pub allow_branch_change: bool,
    /// Registration options.
    pub fit: FitOptions,
    /// The frame of the path; overrides the cell's.
    pub path_frame: Option<PathFrame>,
    /// Whether the tool axis is free; overrides the cell's `tool_axis_free` when given.
    pub tool_axis_free: Option<bool>,
    /// Bounds and resolution of the rotation search about a free tool axis.
    pub tool_axis: ToolAxisParams,
    /// How the uncertainty bounds are computed; its `measurement_sigma_m` (`--sigma-mm`)
    /// overrides the cell's.
    pub uncertainty: robocal_registration::UncertaintyOptions,
    /// Per waypoint of the path, whether the correction leaves it where the CAD cell has it
    /// (a program's home or a motion in another frame, out of the correction's scope): it is
    /// checked there, at the joints the path commands, and counts as not moved. Empty (the
    /// default): every waypoint moves.
    pub unmoved_waypoints: Vec<bool>,
}

impl CalibrateOptions {
    /// The tool-axis treatment for `cell`: the option's `tool_axis_free`, else the cell's.
    pub fn tool_axis_for(&self, cell: &Cell) -> ToolAxis {
        ToolAxis {
            free: self.tool_axis_free.unwrap_or(cell.tool_axis_free),
            params: self.tool_axis,
        }
    }

    /// The uncertainty options for `cell`: the options' sigma, else the cell's.
    pub fn uncertainty_for(&self, cell: &Cell) -> robocal_registration::UncertaintyOptions {
        robocal_registration::UncertaintyOptions {
            measurement_sigma_m: self
                .uncertainty
                .measurement_sigma_m
                .or(cell.measurement_sigma_m),
            ..self.uncertainty
        }
    }
}

/// The result of [`calibrate`]: the registration, the transforms, the moved path and the
/// check/regeneration with its report.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// The fit of the real work object (`base_from_real`), with its diagnostics.
    pub registration: Registration<Base, Real>,
    /// The CAD work object in the base frame.
    pub base_from_virtual: AffineTransform<Base, Virtual>,
    /// The base-frame correction `C = base_from_real * inverse(base_from_virtual)`: a CAD
    /// pose `V` in the base frame is `C * V` on the real object.
    pub base_correction: AffineTransform<Base, Base>,
    /// The thesis's compound transform `inverse(base_from_real) * base_from_virtual` (eq 3.8
    /// of the thesis; reported for comparison, not applied).
    pub real_from_virtual: AffineTransform<Real, Virtual>,
    /// The frame the input path was read in.
    pub path_frame: PathFrame,
    /// The path on the real object, robot base frame.
    pub base_path: Path,
    /// How far each waypoint moved from where the CAD model put it, m.
    pub waypoint_correction_m: Vec<f64>,
    /// The check and regeneration (the chosen branch and every branch tried).
    pub search: BranchSearch,
    /// What the tool-axis search did and the rotation used per segment.
    pub tool_axis: ToolAxisRotation,
    /// `report.json`, with a `calibration` section.
    pub report: Report,
    /// The error bars of the corrected targets and the warnings for plausible mistakes
    /// ([`uncertainty::assess`]).
    pub assessment: uncertainty::Assessment,
}

impl Calibration {
    /// `path` (in `frame`) moved onto the real work object, robot base frame: a base-frame
    /// path by the correction `C`, an object-frame path by `base_from_real`. What
    /// [`calibrate`] checks; here for a second view of the same motions (a cell's path CSV
    /// beside its program).
    pub fn moved_path(&self, path: &Path, frame: PathFrame) -> Path {
        let poses: Vec<_> = path.waypoints.iter().map(|w| w.pose).collect();
        let moved = match frame {
            PathFrame::Base => transform_path(&self.base_correction, &poses),
            PathFrame::Object => transform_path(&self.registration.transform, &poses),
        };
        Path::new(
            path.waypoints
                .iter()
                .zip(&moved.poses)
                .map(|(w, p)| Waypoint {
                    pose: *p,
                    ..w.clone()
                })
                .collect(),
        )
    }

    /// The largest waypoint correction, m.
    pub fn max_waypoint_correction_m(&self) -> f64 {
        self.waypoint_correction_m
            .iter()
            .fold(0.0_f64, |a, b| a.max(*b))
    }
}

/// Calibrates with the step rule of `options.params` ([`Params::rule`]), without progress.
///
/// # Errors
/// As [`calibrate_with_progress`].
pub fn calibrate(
    cell: &Cell,
    pairs: &PointPairs,
    path: &Path,
    options: &CalibrateOptions,
) -> Result<Calibration> {
    calibrate_with_progress(cell, pairs, path, options, &robocal_progress::NoProgress)
}

/// Calibrates `path` (in the cell's or the options' [`PathFrame`]) in `cell` from the
/// measured `pairs` with the step rule of `options.params` ([`Params::rule`], damped with its
/// `w0` and `mu0`), reporting to `progress` (the steps of [`check_path`]).
///
/// # Errors
/// [`Error::Registration`] for pairs that do not determine the work object,
/// [`Error::Path`] for bad parameters or start joints, or when no start configuration
/// reaches the first waypoint.
pub fn calibrate_with_progress(
    cell: &Cell,
    pairs: &PointPairs,
    path: &Path,
    options: &CalibrateOptions,
    progress: &dyn robocal_progress::Progress,
) -> Result<Calibration> {
    calibrate_inner(cell, pairs, path, options, |base_path, start| {
        check_path(
            &cell.robot,
            base_path,
            start,
            &options.params,
            options.allow_branch_change,
            &options.tool_axis_for(cell),
            progress,
        )
    })
}

/// The registration, the moved path and the report around `check` (which checks the path on
/// the real object, robot base frame, from the start joints).
fn calibrate_inner(
    cell: &Cell,
    pairs: &PointPairs,
    path: &Path,
    options: &CalibrateOptions,
    check: impl FnOnce(&Path, Option<&[f64]>) -> Result<PathCheck>,
) -> Result<Calibration> {
    let registered = Registered::new(cell, pairs, &options.fit)?;
    let path_frame = options.path_frame.unwrap_or(cell.path_frame);
    let moved = MovedPath::new(cell, path, options, path_frame, &registered);
    let corrected: Vec<_> = moved
        .moved_poses
        .iter()
        .map(|p| p.translation.vector)
        .collect();
    let mut assessment = uncertainty::assess(
        &uncertainty::AssessInput {
            reach_m: cell.robot.reach_bound_m(),
            base_from_virtual: &cell.base_from_virtual,
            pairs,
            registration: &registered.registration,
            path: &moved.poses,
            path_frame,
            corrected: &corrected,
            correction_m: &moved.waypoint_correction_m,
            unmoved: &options.unmoved_waypoints,
        },
        &options.uncertainty_for(cell),
    );
    assessment.warnings.splice(0..0, cell.warnings());
    let start = options
        .start_joints
        .as_deref()
        .or(cell.start_joints.as_deref());
    let checked = check(&moved.base_path, start)?;
    let mut report = report_of_check(&checked, &cell.robot, start);
    let PathCheck { search, tool_axis } = checked;
    report.extra.insert(
        "calibration".into(),
        registered.report_section(
            path_frame,
            pairs.len(),
            &moved.waypoint_correction_m,
            &assessment.warnings,
        ),
    );
    uncertainty::annotate(&mut report, &assessment);
    if let Some(tool) = &cell.tool_calibration {
        report.extra.insert("tcp".into(), tool.report_section());
    }
    Ok(Calibration {
        registration: registered.registration,
        base_from_virtual: registered.base_from_virtual,
        base_correction: registered.base_correction,
        real_from_virtual: registered.real_from_virtual,
        path_frame,
        base_path: moved.base_path,
        waypoint_correction_m: moved.waypoint_correction_m,
        search,
        tool_axis,
        report,
        assessment,
    })
}

/// The real work object fitted to the measured pairs and the transforms that follow from it.
struct Registered {
    /// `base_from_real`, with its diagnostics.
    registration: Registration<Base, Real>,
    /// The CAD work object in the base frame.
    base_from_virtual: AffineTransform<Base, Virtual>,
    /// The thesis's compound transform `inverse(base_from_real) * base_from_virtual`.
    real_from_virtual: AffineTransform<Real, Virtual>,
    /// `C = base_from_real * inverse(base_from_virtual)` as the 4x4 product.
    c: nalgebra::Matrix4<f64>,
    /// `C` as a transform.
    base_correction: AffineTransform<Base, Base>,
}

impl Registered {
    /// Fits `base_from_real` to `pairs` with the cell's method and composes the base-frame
    /// correction `C = base_from_real * inverse(base_from_virtual)` and `real_from_virtual`.
    fn new(cell: &Cell, pairs: &PointPairs, fit: &FitOptions) -> Result<Registered> {
        let registration = register::<Base, Real>(cell.method, &pairs.base, &pairs.object, fit)?;
        let base_from_virtual: AffineTransform<Base, Virtual> =
            AffineTransform::from_matrix4(&cell.base_from_virtual.to_homogeneous())?;
        let real_from_virtual =
            robocal_registration::real_from_virtual(&registration.transform, &base_from_virtual)?;
        let c = registration.transform.to_matrix4() * base_from_virtual.try_inverse()?.to_matrix4();
        let base_correction: AffineTransform<Base, Base> = AffineTransform::from_matrix4(&c)?;
        Ok(Registered {
            registration,
            base_from_virtual,
            real_from_virtual,
            c,
            base_correction,
        })
    }

    /// `report.json` `calibration`: the fit, its transforms as 4x4 rows, how far each
    /// waypoint moved and the warnings.
    fn report_section(
        &self,
        path_frame: PathFrame,
        n_pairs: usize,
        waypoint_correction_m: &[f64],
        warnings: &[String],
    ) -> serde_json::Value {
        let registration = &self.registration;
        let rows = robocal_io::matrix_rows;
        serde_json::json!({
            "method": registration.method.name(),
            "path_frame": path_frame.as_str(),
            "pairs": n_pairs,
            "residual_rms_m": registration.diagnostics.rms_m,
            "residual_max_m": registration.diagnostics.max_m,
            "outliers": registration.diagnostics.outliers,
            "base_from_real": rows(&registration.transform.to_matrix4()),
            "base_from_virtual": rows(&self.base_from_virtual.to_matrix4()),
            "base_correction": rows(&self.c),
            "real_from_virtual": rows(&self.real_from_virtual.to_matrix4()),
            "orthonormality_error": registration.polar.orthonormality_error,
            "waypoint_correction_m": waypoint_correction_m,
            "warnings": warnings,
        })
    }
}

/// A path moved onto the real work object.
struct MovedPath {
    /// The input poses, in the path's frame.
    poses: Vec<Isometry3<f64>>,
    /// Every pose on the real object, robot base frame (an unmoved waypoint's where the CAD
    /// cell has it).
    moved_poses: Vec<Isometry3<f64>>,
    /// The path of the moved poses, what the check follows.
    base_path: Path,
    /// How far each waypoint moved from where the CAD model put it, m.
    waypoint_correction_m: Vec<f64>,
}

impl MovedPath {
    /// Moves `path` (in `path_frame`) onto the real work object: a base-frame path by `C`,
    /// an object-frame path by `base_from_real`; a waypoint the correction does not move
    /// (`options.unmoved_waypoints`) stays where the CAD cell has it, at the joints the path
    /// commands.
    fn new(
        cell: &Cell,
        path: &Path,
        options: &CalibrateOptions,
        path_frame: PathFrame,
        registered: &Registered,
    ) -> MovedPath {
        let poses: Vec<_> = path.waypoints.iter().map(|w| w.pose).collect();
        // Where the CAD model puts each pose in the base frame, and where it is on the real
        // object.
        let (cad, moved) = match path_frame {
            PathFrame::Base => (
                poses.clone(),
                transform_path(&registered.base_correction, &poses),
            ),
            PathFrame::Object => (
                poses.iter().map(|p| cell.base_from_virtual * p).collect(),
                transform_path(&registered.registration.transform, &poses),
            ),
        };
        let unmoved = |i: usize| options.unmoved_waypoints.get(i).copied().unwrap_or(false);
        let moved_poses: Vec<_> = moved
            .poses
            .iter()
            .enumerate()
            .map(|(i, p)| if unmoved(i) { cad[i] } else { *p })
            .collect();
        let base_path = Path::new(
            path.waypoints
                .iter()
                .zip(&moved_poses)
                .enumerate()
                .map(|(i, (w, p))| Waypoint {
                    pose: *p,
                    joints: if unmoved(i) { w.joints.clone() } else { None },
                    ..w.clone()
                })
                .collect(),
        );
        let waypoint_correction_m: Vec<f64> = cad
            .iter()
            .zip(&moved_poses)
            .map(|(v, p)| (v.translation.vector - p.translation.vector).norm())
            .collect();
        MovedPath {
            poses,
            moved_poses,
            base_path,
            waypoint_correction_m,
        }
    }
}

/// How the rotation about the tool's z axis is treated by a check.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ToolAxis {
    /// The tool is symmetric about its z axis (the cell's `tool_axis_free`): a path that is
    /// not feasible as programmed may be turned about that axis, and the deviation does not
    /// count a turn about it. Default false: the orientation is followed as programmed.
    pub free: bool,
    /// The bounds and resolution of the rotation search (see
    /// [`robocal_pathregen::regenerate_tool_axis_free`]).
    pub params: ToolAxisParams,
}

/// The outcome of [`check_path`]: the branch search and the tool-axis section.
#[derive(Debug, Clone)]
pub struct PathCheck {
    /// The regeneration used (chosen branch, rotated when the tool axis was turned) and the
    /// branches tried.
    pub search: BranchSearch,
    /// What the tool-axis search did and the rotation used per segment.
    pub tool_axis: ToolAxisRotation,
}

/// Feasible and within the allowed deviation.
fn good(regen: &Regeneration) -> bool {
    let v = regen.verdict();
    v.feasible && v.within_max_deviation
}

/// `(feasible, within_max_deviation)`: larger is better.
fn rank(regen: &Regeneration) -> (bool, bool) {
    let v = regen.verdict();
    (v.feasible, v.within_max_deviation)
}

/// The one check every entry point runs; `follow` follows the path from given start joints
/// (with the caller's progress reporting), `progress` gets the searches.
#[allow(clippy::too_many_arguments)]
fn check_core(
    robot: &Robot,
    path: &Path,
    start: Option<&[f64]>,
    params: &Params,
    allow_branch_change: bool,
    tool_axis: &ToolAxis,
    follow: &mut dyn FnMut(&[f64]) -> Result<Regeneration>,
    progress: &dyn robocal_progress::Progress,
) -> Result<PathCheck> {
    if tool_axis.free {
        tool_axis.params.validate()?;
    }
    let axis_search = |regen: Regeneration| -> Result<ToolAxisSearch> {
        if tool_axis.free {
            Ok(search_tool_axis(robot, regen, &tool_axis.params, progress)?)
        } else {
            Ok(ToolAxisSearch {
                rotation: ToolAxisRotation::not_free(path),
                chosen: regen,
            })
        }
    };
    let mut kept: Option<ToolAxisSearch> = None;
    if let Some(q) = start {
        let on_given = axis_search(follow(q)?)?;
        if !allow_branch_change || good(&on_given.chosen) {
            return Ok(PathCheck {
                search: BranchSearch {
                    candidates: Vec::new(),
                    chosen: on_given.chosen,
                    chosen_index: 0,
                    searched: false,
                },
                tool_axis: on_given.rotation,
            });
        }
        kept = Some(on_given);
    }
    let BranchSearch {
        chosen,
        chosen_index,
        candidates,
        searched,
    } = robocal_pathregen::regenerate_best_branch_with(robot, path, start, params, progress)?;
    // The chosen regeneration moves into the tool-axis search (no copy: it is replaced below).
    let on_branch = axis_search(chosen)?;
    // The given start's result (rotated or not) stays unless the other branch is better.
    let (chosen, chosen_index, rotation) = match kept {
        Some(k) if tool_axis.free && rank(&k.chosen) >= rank(&on_branch.chosen) => {
            (k.chosen, 0, k.rotation)
        }
        _ => (on_branch.chosen, chosen_index, on_branch.rotation),
    };
    Ok(PathCheck {
        search: BranchSearch {
            chosen,
            chosen_index,
            candidates,
            searched,
        },
        tool_axis: rotation,
    })
}

/// Follows `path` from `start` with the progress of the step "following path" (samples,
/// advanced after every segment) reported to `progress`.
fn follow_reporting(
    robot: &Robot,
    path: &Path,
    q: &[f64],
    params: &Params,
    progress: &dyn robocal_progress::Progress,
) -> Result<Regeneration> {
    let mut reported = 0usize;
    let mut begun = false;
    let mut on_segment = |done: usize, total: usize| {
        if !begun {
            progress.begin("following path", total as u64);
            begun = true;
        }
        progress.advance(done.saturating_sub(reported) as u64);
        reported = reported.max(done);
    };
    let regen = robocal_pathregen::follow_path_with(robot, path, q, params, &mut on_segment);
    progress.finish();
    Ok(regen?)
}

/// Follows `path` (robot base frame) from `start`, or on the best IK branch, with the step
/// rule of `params`: what `robocal check`, `regenerate`, `calibrate` and Python's `check` run.
///
/// With a start, the path is followed from it, and other branches of the first waypoint are
/// tried only when `allow_branch_change` and the result is infeasible or beyond the allowed
/// deviation (the branch nearest the given joints among the best is taken); without one every
/// branch of the first waypoint is tried. With the tool axis free (`tool_axis`): the path is
/// first followed as programmed, measured without counting turns about the tool axis, and kept
/// unchanged when it is feasible within the allowed deviation; otherwise the rotation about
/// the tool axis is searched ([`robocal_pathregen::search_tool_axis`], a step "tool-axis
/// search") on the same start, and with `allow_branch_change` the other branches are tried as
/// well, the given start's result kept unless another branch's is better. With the axis not
/// free the orientation is followed as programmed.
///
/// Progress goes to `progress`: a step "following path" (samples, advanced after every
/// segment) for each follow, "branch search" (branches) when the search runs, and "branch
/// search (to the end)" when no branch is feasible and the branches stopped at their first
/// infeasible segment are followed on.
///
/// # Errors
/// [`Error::Path`] from the follower, the branch search or bad tool-axis parameters.
#[allow(clippy::too_many_arguments)]
pub fn check_path(
    robot: &Robot,
    path: &Path,
    start: Option<&[f64]>,
    params: &Params,
    allow_branch_change: bool,
    tool_axis: &ToolAxis,
    progress: &dyn robocal_progress::Progress,
) -> Result<PathCheck> {
    let mut follow = |q: &[f64]| follow_reporting(robot, path, q, params, progress);
    check_core(
        robot,
        path,
        start,
        params,
        allow_branch_change,
        tool_axis,
        &mut follow,
        progress,
    )
}

/// The `report.json` of a check: [`report_of`] with its `tool_axis` section.
pub fn report_of_check(check: &PathCheck, robot: &Robot, given: Option<&[f64]>) -> Report {
    let mut report = report_of(&check.search, robot, given);
    report.tool_axis = check.tool_axis.clone();
    report
}

/// The `report.json` of a search, with its branch table when the search ran. `given` are the
/// start joints the user gave (SI), if any: the report records them beside the joints used
/// and whether the start branch changed.
pub fn report_of(search: &BranchSearch, robot: &Robot, given: Option<&[f64]>) -> Report {
    let mut report = Report::new(&search.chosen, robot.name());
    if search.searched {
        report.branches = search.candidates.clone();
    }
    report.set_start(
        given,
        robot.joints().iter().map(|j| j.kind == JointKind::Revolute),
    );
    report
}
