//! `robocal calibrate`: the whole pipeline in one command: register the real work object from
//! measured point pairs, compose the base-frame correction, move the path onto the real work
//! object,
//! check it, regenerate it, and write the report.

use std::path::{Path as FsPath, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use robocal::programs::{Mode, load_program};
use robocal::{
    CalibrateOptions, CellOverrides, LoadedCell, PathFrame, ProgramInput, Subject,
    calibrate_program, calibrate_with_progress, load_cell,
};
use robocal_io::{OutputSet, PointPairs, outputs, path_to_csv};
use robocal_kinematics::nalgebra::{Isometry3, Point3};
use robocal_kinematics::pose::Units;
use robocal_pathregen::Path;
use robocal_report::TerminalProgress;

use super::check::{
    CheckOptions, EXIT_INFEASIBLE, EXIT_REGENERATED, exit_code, mode_parser, read_path,
};
use super::register::read_pairs;
use crate::common::{ChainArgs, PathFrameArg, warn_beyond_reach};
use crate::human::{HumanReport, add_human_outputs, registration_summary};

/// Residual RMS of the point pairs above which the report advises re-measuring, m (0.5 mm:
/// a few times the repeatability of a touched-up industrial robot).
const ACCEPTABLE_RMS_M: f64 = 0.5e-3;

/// The cell file, the frames and the path columns, shown by `robocal calibrate --help`.
const CELL_HELP: &str = "The cell file (TOML; every path in it is relative to the cell file; flags override it):

  robot = \"ur5e\"                  built-in name (indy7, ur5e, puma560, panda) or a .toml/.urdf model
  length_unit = \"mm\"              unit of every length in the file: mm (default) or m
  angle_unit = \"deg\"              unit of every angle in the file: deg (default) or rad
  tool = [0, 0, 150, 0, 0, 0]     flange to TCP x,y,z,u,v,w (R = Rz(w) Ry(v) Rx(u)); optional
  base_from_object = [-620, -180, 15, 0, 0, 12]   the CAD (virtual) work object in the base
                                  frame, x,y,z,u,v,w; or base_from_object_matrix = 4x4 rows
  start_joints = [0, -70, 100, -120, -90, 77]     where the robot is (angle_unit); optional
  pairs = \"pairs.csv\"             measured point pairs (also accepted under [registration])
  path = \"path.csv\"               the path CSV (--path overrides)
  work_object = \"rdkWObj\"         the program's frame of the registered work object (only its
                                  motions are corrected; --work-object, --scope all)
  program = \"glue.script\"         the robot program (URScript, KRL .src, RAPID .mod, Fanuc
                                  .ls): calibrated and written into --out; a `path` beside it
                                  is moved too (corrected_path.csv), as a cross-check
  mode = \"targets\"               how the program is corrected: targets (every target moved;
                                  the default) or frame (only the frame declarations); --mode
  w0 = 0.01                       manipulability below which damping starts (eq 3.17); --w0
  path_frame = \"base\"             frame of the path: base (robot base frame, default) or
                                  object (the work object's frame); --path-frame overrides
  base_link = \"base_link\"         first link of the chain in a URDF (--base-link overrides)
  tip_link = \"tool0\"              last link of the chain in a URDF (--tip-link overrides)
  base_from_model = [0, 0, -330, 0, 0, 0]   the model's base in the robot base frame; optional
  [[controller_joints]]           the controller's joint convention, one table per joint:
                                  sign, offset, coupling = { joint = \"joint_2\", factor = 1 }
  tool_axis_free = true           the tool is symmetric about its z axis (default false): where
                                  the path is not feasible as programmed, the rotation about
                                  the tool axis is searched (--tool-axis-* bounds) and reported
                                  per segment; a feasible path is never changed
  [registration] method = \"rigid\" rigid (default) | similarity | affine | three-point
  [tcp] poses = \"tcp_poses.csv\"  calibrate the tool first (as `robocal tcp`, with the cell's
                                  robot for joint readings) and use it instead of `tool`; also
                                  method = \"4point|5point|6point\" (default: from the roles),
                                  angle_unit (of the poses file; default the cell's) and, for
                                  4point, orientation = [u, v, w] (default: the `tool`'s).
                                  A `tool` beyond the calibration's 95 % bound is a warning;
                                  poses that cannot determine the TCP: exit 2

The point pairs (`base_x_mm,base_y_mm,base_z_mm,object_x_mm,object_y_mm,object_z_mm`, or
`xb,yb,zb,xo,yo,zo` in the cell's length unit: each point measured with the robot in its
base frame, and the same point in work-object coordinates) locate the real work object
(`base_from_real`). A base-frame path `V` becomes `C * V` with the base-frame correction
`C = base_from_real * inverse(base_from_virtual)`; an object-frame path `P` becomes
`base_from_real * P`. Path columns: x,y,z,u,v,w (units in the header, `x_mm`, or by
--length-unit/--angle-unit), optional `move` (J joint move, L linear; default L), `tag`
(approach, process, via; several joined by `|`) and `speed_mm_s`.
The corrected path is checked, regenerated where needed, and every output (robot base
frame) is written into --out, all or nothing. With a program (the cell's `program`, or
--program), the corrected program is written into --out under its own file name(s); in targets
mode every target is written at the pose that was checked (a turn about a free tool axis
included), and the written program is read back and checked again, as written, in the same
run: report.json `written_program` has that verdict. A written program that does worse than
the first check is an error (exit 1) and is not written. Exit codes: 0 feasible as
programmed; 3 not feasible as programmed but regenerated within the allowed deviation, or
feasible with the tool turned about its free axis (the outputs, and a written program, pass
the check); 1 infeasible (also an unreachable first waypoint); 2 bad input.";

/// Arguments of `robocal calibrate` (see [`CELL_HELP`]).
#[derive(Debug, clap::Args)]
#[command(after_help = CELL_HELP)]
#[command(mut_arg("frames", |a| a.conflicts_with("path").help(
    "A frame the program uses but does not define, NAME=FILE.json (base_from_frame). Repeatable"
)))]
#[command(mut_arg("path_frame", |a| a.help(
    "Frame of the path: base or object (overrides the cell's `path_frame`; default base)"
)))]
#[command(mut_arg("base_link", |a| a.help(
    "First link of the robot's chain in a URDF (overrides the cell's `base_link`)"
)))]
#[command(mut_arg("tip_link", |a| a.help(
    "Last link of the robot's chain in a URDF (overrides the cell's `tip_link`)"
)))]
pub(crate) struct Args {
    /// Cell file (TOML), see above.
    #[arg(long)]
    cell: PathBuf,
    /// Point pairs CSV (overrides the cell's `pairs`).
    #[arg(long)]
    pairs: Option<PathBuf>,
    /// The path CSV (instead of the cell's `program` or `path`).
    #[arg(long)]
    path: Option<PathBuf>,
    #[command(flatten)]
    path_frame: PathFrameArg,
    #[command(flatten)]
    chain: ChainArgs,
    /// A robot program (URScript, KRL .src, RAPID .mod, Fanuc .ls) instead of the cell's:
    /// its motions (robot base frame, CAD cell) are checked after the correction, verdicts are
    /// reported per program line, and the corrected program is written into --out.
    #[arg(long, conflicts_with = "path")]
    program: Option<PathBuf>,
    #[command(flatten)]
    frames: super::program::FrameArgs,
    /// How the program is corrected: targets (move every target; the default, or the cell's
    /// `mode`) or frame (change only the frame declarations the targets are relative to).
    #[arg(long, value_parser = mode_parser(), conflicts_with = "path")]
    mode: Option<Mode>,
    /// Which motions of the program move: work-object (only the registered work object's
    /// motions and the joint targets between them; homes and other frames stay byte-identical
    /// and are listed as left as is) or all.
    #[arg(long, default_value = "work-object", value_parser = super::check::scope_parser(), conflicts_with = "path")]
    scope: robocal::programs::Scope,
    /// The registered work object's frame as the program names it (rdkWObj, UF1,
    /// `BASE_DATA[1]`; base for the robot base frame); overrides the cell's `work_object`;
    /// default: the program's one frame other than the robot base.
    #[arg(long, conflicts_with = "path")]
    work_object: Option<String>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// Print report.json on stdout instead of the summary (no progress bars).
    #[arg(long)]
    json: bool,
    /// The noise of each measured coordinate, mm (overrides the cell's
    /// `[registration] measurement_sigma_mm`; default: estimated from the residuals): the
    /// sigma of the 95 % error bars of every corrected target.
    #[arg(long = "sigma-mm", visible_alias = "sigma")]
    sigma_mm: Option<f64>,
    #[command(flatten)]
    check: CheckOptions,
}

/// What every flavour of the run shares: the resolved cell, the pairs, the options.
struct Run<'a> {
    args: &'a Args,
    loaded: LoadedCell,
    pairs: PointPairs,
    pairs_file: PathBuf,
    options: CalibrateOptions,
    units: Units,
    /// Not --quiet, not --json: the summary goes to stdout.
    talk: bool,
}

/// Runs `robocal calibrate`: resolves the cell ([`robocal::load_cell`]), calls
/// [`robocal::calibrate_program`] or [`robocal::calibrate_with_progress`], writes the outputs
/// and prints the summary.
pub(crate) fn run(args: Args) -> Result<ExitCode> {
    let overrides = CellOverrides {
        base_link: args.chain.base_link.clone(),
        tip_link: args.chain.tip_link.clone(),
        path_frame: args.path_frame.path_frame,
        pairs: args.pairs.clone(),
        path: args.path.clone(),
        program: args.program.clone(),
        mode: args.mode,
        ..CellOverrides::default()
    };
    let loaded = load_cell(&args.cell, &overrides)?;
    if matches!(loaded.subject, Some(Subject::Path(_))) {
        args.frames.refuse_without_program()?;
    }
    // A bad --out (an input among the outputs, a folder robocal did not write) fails now, not
    // after the whole computation.
    let mut inputs = loaded.inputs.clone();
    inputs.extend(crate::common::named_files(&args.frames.frames));
    crate::common::check_out(&args.out, robocal_io::OutputKind::Directory, &inputs)?;
    let Some(pairs_file) = loaded.pairs.clone() else {
        bail!("no point pairs: give --pairs or `pairs` in the cell");
    };
    let pairs = read_pairs(&pairs_file, loaded.spec.length_unit)?;
    let params = args.check.params(loaded.spec.w0, &loaded.cell.robot)?;
    let tool_axis = args.check.tool_axis(loaded.cell.tool_axis_free)?;
    let options = CalibrateOptions {
        params: params.clone(),
        start_joints: args.check.start(&loaded.cell.robot)?,
        allow_branch_change: args.check.allow_branch_change,
        tool_axis_free: Some(tool_axis.free),
        tool_axis: tool_axis.params,
        uncertainty: robocal_registration::UncertaintyOptions {
            measurement_sigma_m: match args.sigma_mm {
                Some(s) if !(s.is_finite() && s > 0.0) => {
                    bail!("--sigma-mm: must be a positive number of millimetres, got {s}")
                }
                s => s.map(|s| s * 1e-3),
            },
            ..Default::default()
        },
        ..CalibrateOptions::default()
    };
    let subject = loaded.subject.clone();
    // The tool first (its warnings are the calibration's, printed with the others).
    if let Some(tool) = &loaded.cell.tool_calibration
        && !args.check.quiet
        && !args.json
    {
        out!("{}", tool.summary())?;
    }
    let run = Run {
        args: &args,
        loaded,
        pairs,
        pairs_file,
        options,
        units: args.check.units()?,
        talk: !args.check.quiet && !args.json,
    };
    match subject {
        None => bail!("no path: give --path, --program, or `program` or `path` in the cell"),
        Some(Subject::Path(file)) => run.path(&file),
        Some(Subject::Program(file)) => run.program(&file),
    }
}

impl Run<'_> {
    fn registration_line(&self, cal: &robocal::Calibration) -> Result<()> {
        if self.talk {
            let fit = &cal.registration;
            outln!(
                "registered the real work object ({}, {} pairs): residual RMS {:.3} mm, max {:.3} mm",
                fit.method,
                self.pairs.len(),
                fit.diagnostics.rms_m * 1e3,
                fit.diagnostics.max_m * 1e3
            )?;
        }
        Ok(())
    }

    fn human<'a>(
        &'a self,
        cal: &'a robocal::Calibration,
        cad: &'a Path,
        labels: Option<Vec<String>>,
    ) -> HumanReport<'a> {
        HumanReport {
            title: format!("calibrate {}", self.args.cell.display()),
            command: "calibrate",
            robot: &self.loaded.cell.robot,
            tool: self
                .loaded
                .cell
                .tool_calibration
                .as_ref()
                .map(crate::human::tool_summary),
            regen: &cal.search.chosen,
            cad: Some(cad),
            registration: Some(registration_summary(
                cal,
                ACCEPTABLE_RMS_M,
                "work object (base_from_real)",
            )),
            notes: {
                // The tool calibration's warnings stand in its own section.
                let tool_warnings = self
                    .loaded
                    .cell
                    .tool_calibration
                    .as_ref()
                    .map(robocal::tcp::CellTool::all_warnings)
                    .unwrap_or_default();
                let mut notes = crate::human::tool_axis_notes(&cal.report);
                notes.extend(
                    cal.assessment
                        .warnings
                        .iter()
                        .filter(|w| !tool_warnings.contains(w))
                        .map(|w| format!("Warning: {w}")),
                );
                notes
            },
            bounds: crate::human::waypoint_bounds(cal),
            waypoint_labels: labels,
        }
    }

    fn frame_lines(&self, cal: &robocal::Calibration) -> Result<()> {
        outln!(
            "  path frame: {} ({})",
            cal.path_frame.as_str(),
            match cal.path_frame {
                PathFrame::Base => "corrected by C = base_from_real * inverse(base_from_virtual)",
                PathFrame::Object => "placed by base_from_real",
            }
        )?;
        Ok(())
    }

    /// Calibrates a path CSV.
    fn path(&self, file: &FsPath) -> Result<ExitCode> {
        let cell = &self.loaded.cell;
        let object_path = read_path(file, self.units)?;
        // Where the CAD model puts the path in the base frame; the real work object is close.
        let to_base = match cell.path_frame {
            PathFrame::Base => Isometry3::identity(),
            PathFrame::Object => cell.base_from_virtual,
        };
        if !self.args.check.quiet {
            warn_beyond_reach(
                &cell.robot,
                object_path
                    .waypoints
                    .iter()
                    .map(|w| to_base * Point3::from(w.pose.translation.vector)),
                &file.display().to_string(),
            );
        }
        // The error bars' and the plausibility warnings, before the check runs.
        if !self.args.check.quiet
            && let Ok(pre) =
                robocal::uncertainty::preflight(cell, &self.pairs, &object_path, &self.options)
        {
            for w in &pre.warnings {
                eprintln!("warning: {w}");
            }
        }
        let bars = TerminalProgress::new(self.args.check.quiet || self.args.json);
        let cal = calibrate_with_progress(cell, &self.pairs, &object_path, &self.options, &bars)
            .with_context(|| {
                format!(
                    "calibrating with the pairs of {}",
                    self.pairs_file.display()
                )
            })?;
        self.registration_line(&cal)?;
        let cad = object_path.transformed(&to_base);
        let human = self.human(&cal, &cad, None);
        let mut set = outputs(&cal.search.chosen, &cal.report, &cell.robot, self.units);
        add_corrected_path(&mut set, &cal.base_path, self.units);
        add_human_outputs(&mut set, &human)?;
        set.write_atomically(&self.args.out)?;
        if self.args.json {
            outln!("{}", cal.report.to_json())?;
        } else if self.talk {
            outln!(
                "Calibration moved the program by up to {:.2} mm (real vs CAD work object).",
                cal.max_waypoint_correction_m() * 1e3
            )?;
            self.frame_lines(&cal)?;
            out!("{}", cal.report.summary())?;
            let label = |w: usize| format!("point {}", w + 1);
            out!("{}", robocal::uncertainty::summary(&cal.assessment, &label))?;
            outln!("  outputs written to {}", self.args.out.display())?;
        }
        Ok(exit_code(&cal.report))
    }

    /// Calibrates a robot program and writes the corrected program, checked twice.
    fn program(&self, file: &FsPath) -> Result<ExitCode> {
        let cell = &self.loaded.cell;
        let program = load_program(file, None)?;
        let frames = self.args.frames.frame_map()?;
        if !self.args.check.quiet {
            super::program::warn_unused_frames(&program, &frames);
        }
        let bars = TerminalProgress::new(self.args.check.quiet || self.args.json);
        let correction = robocal::programs::CorrectionOptions {
            scope: self.args.scope,
            work_object: self
                .args
                .work_object
                .clone()
                .or_else(|| self.loaded.spec.work_object.clone()),
            prefer_given: false,
        };
        let input = ProgramInput {
            program: &program,
            frames: &frames,
            mode: self.loaded.mode,
            correction: &correction,
            tool_from: self.loaded.has_tool.then_some("the cell's tool"),
        };
        if !self.args.check.quiet {
            let cad = program_positions(&program, &frames, &cell.robot);
            warn_beyond_reach(&cell.robot, cad, &file.display().to_string());
        }
        let result = calibrate_program(cell, &self.pairs, input, &self.options, &bars)
            .with_context(|| format!("calibrating {}", file.display()))?;
        let cal = &result.calibration;
        if !self.args.check.quiet {
            for w in &cal.assessment.warnings {
                eprintln!("warning: {w}");
            }
        }
        self.registration_line(cal)?;
        let labels = result.cad_path.waypoint_labels();
        let code = exit_code(&cal.report);
        let usable = code == ExitCode::SUCCESS || code == ExitCode::from(EXIT_REGENERATED);
        let report = self.write_program_outputs(&result, &labels, usable)?;
        if self.args.json {
            outln!("{}", report.to_json())?;
        } else if self.talk {
            self.program_summary(&result, &program, &labels)?;
        }
        Ok(self.program_exit(&result, code, usable))
    }

    /// Writes the outputs of a program's calibration into `--out`, all or nothing: the
    /// check's files with the correction verdicts in `report.json`, the human report, the
    /// cell's path CSV moved the same way (a cross-check), and the corrected program when its
    /// own check agrees with the first one (where that check is infeasible it is written for
    /// the reachable part and marked not runnable as is; `usable`: the first check's exit is 0
    /// or 3). Returns the `report.json` written.
    fn write_program_outputs(
        &self,
        result: &robocal::ProgramCalibration,
        labels: &[String],
        usable: bool,
    ) -> Result<robocal_io::Report> {
        let cell = &self.loaded.cell;
        let cal = &result.calibration;
        let cad = result.cad_path.path.clone();
        let human = self.human(cal, &cad, Some(labels.to_vec()));
        let write_program = result.written.agrees;
        // One correction verdict per motion, in file order, beside the check's report.
        let mut report = cal.report.clone();
        if let Some(w) = report.extra.get_mut("written_program") {
            w["written_to_out"] = write_program.into();
            w["runnable_as_written"] = (write_program && usable).into();
        }
        report
            .extra
            .insert("program".into(), result.verdicts_json());
        let mut set = outputs(&cal.search.chosen, &report, &cell.robot, self.units);
        add_human_outputs(&mut set, &human)?;
        if let Some(csv) = &self.loaded.cross_check_path {
            // The cell's path CSV: the same motions, moved the same way (a cross-check).
            let path = read_path(csv, self.units)?;
            add_corrected_path(
                &mut set,
                &cal.moved_path(&path, self.loaded.cell.path_frame),
                self.units,
            );
        }
        if write_program {
            for f in &result.corrected.files {
                if set.get(&f.file_name).is_some() {
                    bail!(
                        "the program file name '{}' collides with an output of calibrate",
                        f.file_name
                    );
                }
                set.add_bytes(f.file_name.clone(), f.bytes.clone());
            }
        }
        set.write_atomically(&self.args.out)?;
        Ok(report)
    }

    /// The exit of a program's calibration (`code`: the first check's): 1 with an error when
    /// the written program does worse than the first check (it was not written), a warning
    /// when it was written but is not runnable as is, 4 for a usable program with a motion in
    /// scope not corrected exactly.
    fn program_exit(
        &self,
        result: &robocal::ProgramCalibration,
        code: ExitCode,
        usable: bool,
    ) -> ExitCode {
        let written = &result.written;
        if !written.agrees {
            let at = written.first_problem().map_or(String::new(), |l| {
                format!(" (first at {})", l.motion.label())
            });
            eprintln!(
                "error: the corrected program, read back and checked as written, is {} while the \
                 check of the corrected path was {}{at}; the program was not written (report.json \
                 `written_program` has the per-line verdicts)",
                written.verdict.as_str(),
                written.expected.as_str()
            );
            return ExitCode::from(EXIT_INFEASIBLE);
        }
        if !usable && !self.args.check.quiet {
            eprintln!(
                "warning: the corrected program in {} is NOT runnable as is: checked as written it \
                 is {} (report.json `written_program` has the per-line verdicts)",
                self.args.out.display(),
                written.verdict.as_str()
            );
        }
        if !result.corrected.fully_corrected() && usable {
            // Written, but a motion in scope is not corrected exactly: the verdicts say which
            // (0 and 3 are kept for fully corrected programs).
            return ExitCode::from(super::program::EXIT_PARTLY_CORRECTED);
        }
        code
    }
}

impl Run<'_> {
    /// The terminal summary of a program's calibration: verdicts, per-line table, the
    /// correction in the controller's notation, notes, what moved, the check, the error bars
    /// and the second check.
    fn program_summary(
        &self,
        result: &robocal::ProgramCalibration,
        program: &robocal::programs::Program,
        labels: &[String],
    ) -> Result<()> {
        let cal = &result.calibration;
        out!("{}", super::program::verdict_summary(&result.corrected))?;
        out!("{}", robocal::program::line_table(&result.lines))?;
        let dialect = program.dialect;
        let c = super::program::rigid_of(&cal.base_correction)?;
        outln!(
            "correction C in {} notation: {}",
            program.dialect,
            dialect.notation(&c)
        )?;
        for n in &result.corrected.notes {
            outln!("{}:{}: {}", n.file, n.line, n.message)?;
        }
        outln!("{}", result.moved.summary())?;
        out!("{}", cal.report.summary_named(labels))?;
        let label = |w: usize| {
            labels
                .get(w)
                .cloned()
                .unwrap_or_else(|| format!("point {}", w + 1))
        };
        out!("{}", robocal::uncertainty::summary(&cal.assessment, &label))?;
        outln!("{}", written_line(result))?;
        outln!("  outputs written to {}", self.args.out.display())?;
        Ok(())
    }
}

/// The line stating the second check: the written program's own verdict.
fn written_line(result: &robocal::ProgramCalibration) -> String {
    let names: Vec<&str> = result
        .corrected
        .files
        .iter()
        .map(|f| f.file_name.as_str())
        .collect();
    let w = &result.written;
    format!(
        "  corrected program {} ({} mode, {} target(s)/frame(s) changed{}): read back and \
         checked again as written: {}, max deviation {:.3} mm{}",
        names.join(" + "),
        result.mode,
        result.corrected.changed,
        if result.calibration.tool_axis.rotated() {
            ", the turn about the tool axis written into the targets"
        } else {
            ""
        },
        w.verdict.as_str().to_uppercase(),
        w.check.report.max_position_deviation_m * 1e3,
        if w.agrees {
            ""
        } else {
            " -- DISAGREES with the first check"
        }
    )
}

/// Adds `corrected_path.csv` (the path moved onto the real object, before the check).
fn add_corrected_path(set: &mut OutputSet, path: &Path, units: Units) {
    set.add(
        "corrected_path.csv",
        format!(
            "# frame: base (robot base frame): the input path moved onto the real work \
             object, before the check; R = Rz(w) Ry(v) Rx(u)\n{}",
            path_to_csv(path, units)
        ),
    );
}

/// The CAD positions of a program's stated targets, for the reach warning.
fn program_positions(
    program: &robocal::programs::Program,
    frames: &std::collections::HashMap<String, Isometry3<f64>>,
    robot: &robocal_kinematics::Robot,
) -> Vec<Point3<f64>> {
    robocal::programs::base_path(program, frames, Some(robot))
        .map(|(motions, _)| {
            motions
                .iter()
                .filter_map(|m| m.pose.map(|p| Point3::from(p.translation.vector)))
                .collect()
        })
        .unwrap_or_default()
}
