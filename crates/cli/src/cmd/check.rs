//! `robocal check`: feasibility check of a path; shared options and plumbing of `check`,
//! `regenerate`, `calibrate` and `tune`.
//!
//! Exit codes (see [`EXIT_CODES`]): 0 feasible as programmed; 3 not feasible as programmed
//! but regenerated within the allowed deviation (the outputs are usable); 1 infeasible
//! (including an unreachable first waypoint; the report is printed or written all the same);
//! 2 bad input or an I/O error.

use std::path::{Path as FsPath, PathBuf};
use std::process::ExitCode;

use anyhow::{Result, bail};
use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use robocal::PathCheck;
use robocal::programs::Mode;
use robocal_ik::{ErrorMeasure, StepRuleKind};
use robocal_io::{CsvOptions, Report, outputs, parse_path_csv, read_text};
use robocal_kinematics::{
    Robot,
    pose::{AngleUnit, LengthUnit, Units},
};
use robocal_pathregen::{Params, Path};
use robocal_progress::Progress;
use robocal_report::TerminalProgress;

use crate::common::{RobotArg, ToolArg, joints_to_si, parse_list, warn_beyond_reach};
use crate::human::{HumanReport, add_human_outputs};

/// `--rule`: every [`StepRuleKind`] with its description in the help.
fn rule_parser() -> impl TypedValueParser<Value = StepRuleKind> {
    PossibleValuesParser::new(
        StepRuleKind::ALL.map(|kind| PossibleValue::new(kind.name()).help(kind.description())),
    )
    .try_map(|name| name.parse::<StepRuleKind>())
}

/// `--mode`: every correction [`Mode`] of a program.
pub(crate) fn mode_parser() -> impl TypedValueParser<Value = Mode> {
    PossibleValuesParser::new(Mode::ALL.map(Mode::as_str)).try_map(|name| name.parse::<Mode>())
}

/// `--scope`: every [`robocal::programs::Scope`].
pub(crate) fn scope_parser() -> impl TypedValueParser<Value = robocal::programs::Scope> {
    use robocal::programs::Scope;
    PossibleValuesParser::new(Scope::ALL.map(Scope::as_str)).try_map(|name| name.parse::<Scope>())
}

/// `--error-measure`: every [`ErrorMeasure`].
fn measure_parser() -> impl TypedValueParser<Value = ErrorMeasure> {
    PossibleValuesParser::new(ErrorMeasure::ALL.map(ErrorMeasure::name))
        .try_map(|name| name.parse::<ErrorMeasure>())
}

/// Options shared by `check`, `regenerate` and `calibrate`.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct CheckOptions {
    /// Start joints q1..qn (degrees unless --angle-unit rad): where the robot is when the
    /// program starts. They are kept (see --allow-branch-change). Without them every IK branch
    /// of the first waypoint is tried and the best one is taken (the summary says so).
    #[arg(long, allow_hyphen_values = true)]
    pub start_joints: Option<String>,
    /// Unit of angles in the path file and the start joints: deg or rad.
    #[arg(long, default_value = "deg", value_parser = clap::value_parser!(AngleUnit))]
    pub angle_unit: AngleUnit,
    /// Unit of lengths in the path file: mm or m.
    #[arg(long, default_value = "mm", value_parser = clap::value_parser!(LengthUnit))]
    pub length_unit: LengthUnit,
    /// Manipulability below which damping starts (eq 3.17), SI, absolute [default: the
    /// cell's `w0`, else 0.62 x the robot's median manipulability over its joint space (the
    /// thesis's 0.01 on its robot restated relative to the robot; the summary states it)].
    #[arg(long)]
    pub w0: Option<f64>,
    /// Damping at W = 0 (eq 3.17).
    #[arg(long, default_value_t = 0.1)]
    pub mu0: f64,
    /// Closed-loop gain K (0 < K < 2).
    #[arg(long, default_value_t = 1.0)]
    pub gain: f64,
    /// Position tolerance epsilon per sample, mm.
    #[arg(long, alias = "epsilon-mm", default_value_t = 0.01)]
    pub position_tolerance_mm: f64,
    /// Rotation tolerance per sample, degrees.
    #[arg(long, alias = "epsilon-deg", default_value_t = 0.0057)]
    pub rotation_tolerance_deg: f64,
    /// Maximum IK iterations per sample.
    #[arg(long, default_value_t = 50)]
    pub max_iterations: usize,
    /// Interpolation step of linear moves, mm.
    #[arg(long, default_value_t = 1.0)]
    pub step_mm: f64,
    /// Interpolation step of linear moves, degrees.
    #[arg(long, default_value_t = 0.5)]
    pub step_deg: f64,
    /// Largest allowed position deviation of the regenerated path, mm.
    #[arg(long, default_value_t = 1.0)]
    pub max_deviation_mm: f64,
    /// Largest allowed rotation deviation, degrees.
    #[arg(long, default_value_t = 1.0)]
    pub max_deviation_deg: f64,
    /// Largest joint step between samples before it counts as a joint jump, degrees.
    #[arg(long, default_value_t = 2.8648)]
    pub max_joint_step_deg: f64,
    /// Step rule, as in `robocal ik`: wdls (default: weighted DLS with eq 3.17 damping),
    /// dls-manip (plain DLS with the same eq 3.17 damping); both take --w0/--mu0 (whose
    /// defaults are the values `robocal ik` uses). Every other rule (dls, dls-sigma, sdls, lm,
    /// pinv, transpose, newton) keeps its own parameters.
    #[arg(long, default_value = "wdls", value_parser = rule_parser())]
    pub rule: StepRuleKind,
    /// IK error measure: geometric (default) or rpy (the thesis's pose-vector difference).
    #[arg(long, default_value = "geometric", value_parser = measure_parser())]
    pub error_measure: ErrorMeasure,
    /// With --start-joints: when the path from them is infeasible or beyond the allowed
    /// deviation, try the other IK branches of the first waypoint and start on the best one
    /// (the nearest to the given joints among the best); the change is printed joint by joint
    /// and recorded in report.json (branch_changed). Without this flag the given joints are kept.
    #[arg(long)]
    pub allow_branch_change: bool,
    /// The tool is symmetric about its z axis (glue, welding, deburring): where the path is
    /// not feasible as programmed, search the rotation about the tool axis along the path
    /// (bounded by --tool-axis-max-deg and --tool-axis-rate-deg-per-mm) and report it per
    /// segment; a turn about the tool axis does not count as deviation. A feasible path is
    /// never changed. For `calibrate` the cell's `tool_axis_free = true` does the same.
    #[arg(long)]
    pub tool_axis_free: bool,
    /// With a free tool axis: largest change of the rotation about it, degrees per mm of path
    /// (0: one constant rotation for the whole path).
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true)]
    pub tool_axis_rate_deg_per_mm: f64,
    /// With a free tool axis: largest rotation about it either way, degrees (at most 180).
    #[arg(long, default_value_t = 180.0, allow_hyphen_values = true)]
    pub tool_axis_max_deg: f64,
    /// With a free tool axis: step of the candidate rotations, degrees.
    #[arg(long, default_value_t = 5.0, allow_hyphen_values = true)]
    pub tool_axis_grid_deg: f64,
    /// With a free tool axis: largest distance between the points where a rotation is chosen
    /// along a linear move, mm.
    #[arg(long, default_value_t = 10.0, allow_hyphen_values = true)]
    pub tool_axis_knot_mm: f64,
    /// No progress bars and no summary (errors still go to stderr; the exit code says the
    /// verdict).
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

impl CheckOptions {
    /// The parameters these options describe, `W0` from `--w0`, else `cell_w0` (the cell's
    /// `w0`), both absolute, else relative to `robot` ([`Params::with_w0_relative_to`]); a
    /// flag out of its domain is an error naming the flag in its own unit (`--step-mm must be
    /// > 0, got -5`).
    pub(crate) fn params(&self, cell_w0: Option<f64>, robot: &Robot) -> Result<Params> {
        let given = self.w0.or(cell_w0);
        let w0 = given.unwrap_or(Params::default().w0);
        // W0 is checked with the others by `Params::validate`, once, whichever source it came
        // from (the flag or the cell).
        for (flag, value) in [
            ("--mu0", self.mu0),
            ("--gain", self.gain),
            ("--position-tolerance-mm", self.position_tolerance_mm),
            ("--rotation-tolerance-deg", self.rotation_tolerance_deg),
            ("--step-mm", self.step_mm),
            ("--step-deg", self.step_deg),
            ("--max-deviation-mm", self.max_deviation_mm),
            ("--max-deviation-deg", self.max_deviation_deg),
            ("--max-joint-step-deg", self.max_joint_step_deg),
        ] {
            if !(value.is_finite() && value > 0.0) {
                bail!("{flag} must be > 0 (and finite), got {value}");
            }
        }
        if self.gain >= 2.0 {
            bail!(
                "--gain must be below 2 for a stable closed loop, got {}",
                self.gain
            );
        }
        if self.max_iterations == 0 {
            bail!("--max-iterations must be at least 1, got 0");
        }
        let p = Params {
            rule: self.rule,
            w0,
            mu0: self.mu0,
            gain: self.gain,
            position_tolerance_m: self.position_tolerance_mm * 1e-3,
            rotation_tolerance_rad: self.rotation_tolerance_deg.to_radians(),
            max_iterations: self.max_iterations,
            step_length_m: self.step_mm * 1e-3,
            step_angle_rad: self.step_deg.to_radians(),
            max_deviation_position_m: self.max_deviation_mm * 1e-3,
            max_deviation_rotation_rad: self.max_deviation_deg.to_radians(),
            max_joint_step_rad: self.max_joint_step_deg.to_radians(),
            error_measure: self.error_measure,
            ..Params::default()
        };
        let p = match given {
            Some(_) => p,
            None => p.with_w0_relative_to(robot),
        };
        p.validate()?;
        Ok(p)
    }

    /// The tool-axis treatment: free when `--tool-axis-free` or `cell_free` (the cell's
    /// `tool_axis_free`); a flag out of its domain is an error naming the flag.
    pub(crate) fn tool_axis(&self, cell_free: bool) -> Result<robocal::ToolAxis> {
        let rate = self.tool_axis_rate_deg_per_mm;
        if !(rate.is_finite() && rate >= 0.0) {
            bail!("--tool-axis-rate-deg-per-mm must be >= 0 (and finite), got {rate}");
        }
        let max = self.tool_axis_max_deg;
        if !(max.is_finite() && max > 0.0 && max <= 180.0) {
            bail!("--tool-axis-max-deg must be in (0, 180], got {max}");
        }
        for (flag, value) in [
            ("--tool-axis-grid-deg", self.tool_axis_grid_deg),
            ("--tool-axis-knot-mm", self.tool_axis_knot_mm),
        ] {
            if !(value.is_finite() && value > 0.0) {
                bail!("{flag} must be > 0 (and finite), got {value}");
            }
        }
        let params = robocal_pathregen::ToolAxisParams {
            max_rate_rad_per_m: rate.to_radians() * 1e3,
            max_angle_rad: max.to_radians(),
            grid_step_rad: self.tool_axis_grid_deg.to_radians(),
            knot_spacing_m: self.tool_axis_knot_mm * 1e-3,
        };
        if let Err(e) = params.validate() {
            bail!("--tool-axis-grid-deg {}: {e}", self.tool_axis_grid_deg);
        }
        Ok(robocal::ToolAxis {
            free: self.tool_axis_free || cell_free,
            params,
        })
    }

    /// Units of the path file.
    pub(crate) fn units(&self) -> Result<Units> {
        Ok(Units {
            length: self.length_unit,
            angle: self.angle_unit,
        })
    }

    /// Start joints in SI, if given.
    pub(crate) fn start(&self, robot: &Robot) -> Result<Option<Vec<f64>>> {
        let Some(text) = &self.start_joints else {
            return Ok(None);
        };
        let angle = self.angle_unit;
        let length = if angle == AngleUnit::Rad {
            LengthUnit::M
        } else {
            LengthUnit::Mm
        };
        Ok(Some(joints_to_si(
            "--start-joints",
            robot,
            &parse_list("--start-joints", text)?,
            angle,
            length,
        )?))
    }
}

/// Reads and parses a path CSV.
pub(crate) fn read_path(file: &FsPath, units: Units) -> Result<Path> {
    let text = read_text(file)?;
    let opts = CsvOptions {
        units,
        source_name: file.display().to_string(),
    };
    Ok(parse_path_csv(&text, &opts)?)
}

/// Follows the path (from the start, or on the best branch; with `--tool-axis-free` the
/// rotation about the tool axis is searched where needed) and returns the outcome; shows
/// progress bars on stderr (path following, branch search, tool-axis search) unless
/// `--quiet` or stderr is not a terminal. `cell_tool_axis_free` is the cell's
/// `tool_axis_free` (false without a cell). Warns first (stderr) when waypoints lie far
/// beyond the robot's reach (`source` names the path in the warning).
pub(crate) fn run_check(
    robot: &Robot,
    path: &Path,
    source: &str,
    start: Option<&[f64]>,
    opts: &CheckOptions,
    params: &Params,
    cell_tool_axis_free: bool,
) -> Result<PathCheck> {
    let tool_axis = opts.tool_axis(cell_tool_axis_free)?;
    if !opts.quiet {
        warn_beyond_reach(
            robot,
            path.waypoints
                .iter()
                .map(|w| w.pose.translation.vector.into()),
            source,
        );
    }
    let bars = TerminalProgress::new(opts.quiet);
    let search = robocal::check_path(
        robot,
        path,
        start,
        params,
        opts.allow_branch_change,
        &tool_axis,
        &bars,
    );
    bars.finish();
    Ok(search?)
}

/// The report of a check, with its branch table, the given start joints and the tool-axis
/// section.
pub(crate) fn report_of(check: &PathCheck, robot: &Robot, given: Option<&[f64]>) -> Report {
    robocal::report_of_check(check, robot, given)
}

/// Writes every output of the run into `dir`, all or nothing: the CSV files and
/// `report.json` (`robocal-io`), the figures, `report.md` and `report.html`
/// (`robocal-report`, see [`crate::human`]).
pub(crate) fn write_outputs(
    dir: &FsPath,
    report: &Report,
    units: Units,
    human: &HumanReport<'_>,
) -> Result<()> {
    let mut set = outputs(human.regen, report, human.robot, units);
    add_human_outputs(&mut set, human)?;
    Ok(set.write_atomically(dir)?)
}

/// Arguments of `robocal check`.
///
/// Without a cell the path is in the robot base frame.
///
/// Exit codes: 0 feasible as programmed; 3 not feasible as programmed, but the regenerated
/// path stays within the allowed deviation (usable); 1 infeasible (also an unreachable first
/// waypoint); 2 bad input. The report is printed in every case but 2.
#[derive(Debug, clap::Args)]
#[command(mut_arg("robot", |a| a.required_unless_present("cell").help(
    "Robot: built-in name (indy7, ur5e, puma560, panda, kr6_r900, irb120, lrmate200id) or a \
     .toml / .urdf model file (default: the --cell file's)"
)))]
#[command(mut_arg("frames", |a| a.help(
    "With --program: a frame the program uses but does not define, NAME=FILE.json (base_from_frame). Repeatable"
)))]
#[command(mut_arg("tool", |a| a.help(
    "Tool (flange to TCP) as x,y,z,u,v,w in mm and degrees; without it the flange follows the path"
)))]
pub(crate) struct Args {
    #[command(flatten)]
    pub robot: RobotArg,
    /// Path CSV: `x,y,z,u,v,w[,move][,tag][,speed]` (mm and degrees unless the units say
    /// otherwise; default: the --cell file's `path`).
    #[arg(long, conflicts_with = "program")]
    pub path: Option<PathBuf>,
    #[command(flatten)]
    pub cell: super::cellargs::CellArgs,
    /// A robot program instead of a path (URScript, KRL .src, RAPID .mod, Fanuc .ls): its
    /// motions are checked in the robot base frame with the program's tool (unless --tool) and
    /// the verdicts are reported per program line.
    #[arg(long)]
    pub program: Option<PathBuf>,
    /// Dialect of --program (urscript, krl, rapid, fanuc-ls, inform); default: from the
    /// extension.
    #[arg(long, requires = "program", value_parser = super::program::dialect_parser(), ignore_case = true)]
    pub dialect: Option<robocal::programs::DialectRef>,
    /// With --program: check the corrected program, every base-frame pose moved by this
    /// correction C (real = C * virtual, `{"matrix": [[4x4]]}`, metres).
    #[arg(long, requires = "program")]
    pub transform: Option<PathBuf>,
    #[command(flatten)]
    pub frames: super::program::FrameArgs,
    #[command(flatten)]
    pub tool: ToolArg,
    /// Print the report.json document to stdout instead of the summary.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub check: CheckOptions,
}

/// Loads the robot with an optional `--tool`.
pub(crate) fn robot_with_tool(robot: &RobotArg, tool: &ToolArg) -> Result<Robot> {
    let mut robot = robot.require()?;
    if let Some(tool) = tool.tool()? {
        robot = robot.with_tool(tool)?;
    }
    Ok(robot)
}

/// Runs `robocal check`.
pub(crate) fn run(args: Args) -> Result<ExitCode> {
    let flags = super::cellargs::Flags {
        robot: &args.robot,
        tool: &args.tool,
        path: args.path.as_deref(),
        program: args.program.as_deref(),
    };
    if args.cell.cell.is_none() && args.cell.frame.path_frame.is_some() && args.program.is_some() {
        bail!("--path-frame does not apply to --program (its frames are the program's)");
    }
    if args.cell.cell.is_none()
        && let Some(program) = &args.program
    {
        return run_program(&args, None, program);
    }
    let setup = args.cell.setup(flags, &args.check)?;
    if let Some(program) = setup.program_file.clone() {
        return run_program(&args, Some(&setup), &program);
    }
    args.frames.refuse_without_program()?;
    let checked = super::cellargs::Checked::from_setup(setup, &args.check)?;
    let report = &checked.report;
    if args.json {
        outln!("{}", report.to_json())?;
    } else if !args.check.quiet {
        out!("{}", checked.summary())?;
    }
    Ok(exit_code(report))
}

/// The exit codes of `check`, `regenerate` and `calibrate`, as printed in `--help`.
pub(crate) const EXIT_CODES: &str = "Exit codes: 0 feasible as programmed; 3 not feasible as programmed, but regenerated within the allowed deviation, or made feasible by turning a free tool axis (the outputs are usable); 1 infeasible (also an unreachable first waypoint, with or without --start-joints); 2 bad input or an I/O error.";

/// Exit code of a feasible path.
pub(crate) const EXIT_FEASIBLE: u8 = 0;
/// Exit code of an infeasible path.
pub(crate) const EXIT_INFEASIBLE: u8 = 1;
/// Exit code of a path that is not feasible as programmed but regenerated within the allowed
/// deviation.
pub(crate) const EXIT_REGENERATED: u8 = 3;

/// 0 feasible, 3 regenerated within the allowed deviation (also a feasible path that needed
/// the tool turned about its free axis: not as programmed), 1 infeasible.
pub(crate) fn exit_code(report: &Report) -> ExitCode {
    ExitCode::from(if report.feasible && !report.tool_axis.rotated() {
        EXIT_FEASIBLE
    } else if report.within_max_deviation {
        EXIT_REGENERATED
    } else {
        EXIT_INFEASIBLE
    })
}

/// Whether `err` says the path is infeasible rather than the input bad: no configuration
/// reaches the first waypoint, or the turn about a free tool axis that made it feasible (or
/// the poses a regeneration reached) cannot be written into the program (exit 1, not 2).
pub(crate) fn is_infeasibility(err: &anyhow::Error) -> bool {
    err.chain().any(|e| {
        matches!(
            e.downcast_ref::<robocal_pathregen::PathError>(),
            Some(robocal_pathregen::PathError::NoStartConfiguration { .. })
        ) || matches!(
            e.downcast_ref::<robocal::Error>(),
            Some(robocal::Error::Path(
                robocal_pathregen::PathError::NoStartConfiguration { .. }
            ))
        ) || matches!(
            e.downcast_ref::<robocal::Error>(),
            Some(
                robocal::Error::TurnNotWritable { .. }
                    | robocal::Error::RegeneratedNotWritable { .. }
            )
        )
    })
}

/// `check --program` (or `check --cell` with the cell's program): the program's motions as
/// a base-frame path (optionally corrected by `--transform`), checked by the facade
/// ([`robocal::check_program`]) and reported per program line. With a cell, the robot, tool,
/// start joints and `tool_axis_free` are the cell's (each overridden by its flag); the program
/// is checked as programmed, in the CAD cell.
fn run_program(
    args: &Args,
    setup: Option<&super::cellargs::Setup>,
    file: &FsPath,
) -> Result<ExitCode> {
    use super::program::{ProgramArg, ProgramRobot};
    let program = ProgramArg {
        program: file.to_path_buf(),
        dialect: args.dialect,
    }
    .load()?;
    let robot_arg = ProgramRobot {
        robot: args.robot.clone(),
        tool: args.tool.clone(),
        frames: args.frames.clone(),
    };
    let (robot, start, cell_free, cell_w0) = match setup {
        Some(s) => (s.robot.clone(), s.start.clone(), s.tool_axis_free, s.w0),
        None => {
            let Some(robot) = robot_arg.robot(&program)? else {
                bail!("--robot is required");
            };
            let start = args.check.start(&robot)?;
            (robot, start, false, None)
        }
    };
    let frames = robot_arg.frame_map()?;
    let mut path = robocal::ProgramPath::new(&program, &frames, Some(&robot))?;
    // Everything the check and its report need is in the path now (file, line and target name
    // per motion): the parsed program (about 1 KB per motion, with its bytes) goes before the
    // samples are recorded.
    drop(program);
    let start = corrected_or_commanded(&mut path, &robot, args.transform.as_deref(), start)?;
    // The base-frame motions were needed only for the joint targets: they go before the
    // branch search records its samples.
    path.release_path_motions();
    let source = file.display().to_string();
    let params = args.check.params(cell_w0, &robot)?;
    let tool_axis = args.check.tool_axis(cell_free)?;
    if !args.check.quiet {
        warn_beyond_reach(
            &robot,
            path.path
                .waypoints
                .iter()
                .map(|w| w.pose.translation.vector.into()),
            &source,
        );
    }
    let bars = TerminalProgress::new(args.check.quiet || args.json);
    let setup = robocal::program::CheckSetup {
        robot: &robot,
        params: &params,
        start: start.as_deref(),
        allow_branch_change: args.check.allow_branch_change,
        tool_axis,
    };
    let checked = robocal::check_program(&path, &setup, &bars);
    bars.finish();
    let checked = checked?;
    print_program_check(args, &path, &checked)?;
    Ok(exit_code(&checked.report))
}

/// Moves the program's path by `--transform` (`transform`), or else has its joint targets
/// checked as commanded: reached at the program's joints (not re-solved; a corrected program
/// re-solves them), the check starting from the first one unless `start` is given. Returns
/// the start joints.
///
/// # Errors
/// A bad transform file, a first joint target without one value per joint.
fn corrected_or_commanded(
    path: &mut robocal::ProgramPath,
    robot: &Robot,
    transform: Option<&FsPath>,
    start: Option<Vec<f64>>,
) -> Result<Option<Vec<f64>>> {
    use super::program::read_correction;
    Ok(match transform {
        Some(t) => {
            let c = read_correction(t)?;
            path.path = path.path.transformed(&c);
            start
        }
        None => {
            path.command_joint_targets(robot);
            match start {
                Some(q) => Some(q),
                None => path.first_joint_target(robot)?,
            }
        }
    })
}

/// Prints a program check: the notes on stderr (kept with --json, so stdout stays the
/// report), then `report.json` with --json, else the summary and the per-line table.
fn print_program_check(
    args: &Args,
    path: &robocal::ProgramPath,
    checked: &robocal::ProgramCheck,
) -> Result<()> {
    if !args.check.quiet {
        for n in &path.notes {
            eprintln!("{}:{}: {}", n.file, n.line, n.message);
        }
    }
    if args.json {
        outln!("{}", checked.to_json())?;
    } else if !args.check.quiet {
        out!("{}", checked.report.summary_named(&path.waypoint_labels()))?;
        out!("{}", robocal::program::line_table(&checked.lines))?;
    }
    Ok(())
}
