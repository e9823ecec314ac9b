//! `--cell` and `--path-frame` for `check` and `regenerate`: the robot, tool, chain, start
//! joints, program, path and path frame of a cell file (the one `calibrate` reads, resolved by
//! the same [`robocal::load_cell`]), each overridden by its own flag, so a cell's set-up is not
//! retyped and the tool is not silently forgotten.

use std::path::{Path as FsPath, PathBuf};

use anyhow::{Result, bail};
use robocal::{CellOverrides, PathFrame, Subject, load_cell};
use robocal_kinematics::{Robot, nalgebra::Isometry3};
use robocal_pathregen::{Path, Waypoint};

use super::check::{CheckOptions, read_path};
use crate::common::{PathFrameArg, RobotArg, ToolArg};

/// `--cell` and `--path-frame`.
#[derive(Debug, Clone, Default, clap::Args)]
pub(crate) struct CellArgs {
    /// Cell file (TOML, as `calibrate` reads it): the robot, tool, base_link/tip_link, start
    /// joints, path and path frame come from it unless given by their own flags. The path is
    /// checked as programmed (the CAD cell): no registration, no correction.
    #[arg(long, value_name = "FILE")]
    pub cell: Option<PathBuf>,
    #[command(flatten)]
    pub frame: PathFrameArg,
}

/// What `check` and `regenerate` run on.
pub(crate) struct Setup {
    /// The robot with its tool.
    pub robot: Robot,
    /// Whether a tool was given (by --tool or the cell).
    pub has_tool: bool,
    /// The path CSV, when --path or the cell names one.
    pub path_file: Option<PathBuf>,
    /// The robot program to check, when --program or the cell names one (and --path is not
    /// given).
    pub program_file: Option<PathBuf>,
    /// Start joints (SI, model convention): --start-joints, else the cell's.
    pub start: Option<Vec<f64>>,
    /// The frame the path is read in.
    pub path_frame: PathFrame,
    /// The cell's CAD work object in the base frame, when a cell was given.
    pub base_from_object: Option<Isometry3<f64>>,
    /// The cell's `tool_axis_free` (false without a cell; `--tool-axis-free` also frees it).
    pub tool_axis_free: bool,
    /// Every file the set-up reads or names: the cell, the robot model, the path, the program
    /// (an output must not overwrite them).
    pub inputs: Vec<PathBuf>,
    /// The cell's `w0`, if it states one.
    pub w0: Option<f64>,
}

/// The flags of `check` and `regenerate` that a cell's fields stand in for.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Flags<'a> {
    /// `--robot` with its chain links.
    pub robot: &'a RobotArg,
    /// `--tool`.
    pub tool: &'a ToolArg,
    /// `--path`.
    pub path: Option<&'a FsPath>,
    /// `--program` (`check` only).
    pub program: Option<&'a FsPath>,
}

impl CellArgs {
    /// The set-up from the flags (`--robot`, `--tool`, `--path`, `--program`, the chain links
    /// and the check options) and the cell, resolved by [`robocal::load_cell`]; flags win.
    ///
    /// # Errors
    /// Neither --robot nor --cell, a bad cell file or robot, `--path-frame object` without a
    /// cell, bad --tool or --start-joints.
    pub(crate) fn setup(&self, flags: Flags<'_>, opts: &CheckOptions) -> Result<Setup> {
        let tool = flags.tool.tool()?;
        let frame_flag = self.frame.path_frame;
        let Some(cell_file) = &self.cell else {
            return setup_without_cell(flags, opts, tool, frame_flag);
        };
        let overrides = CellOverrides {
            robot: flags.robot.spec().map(str::to_string),
            base_link: flags.robot.chain.base_link.clone(),
            tip_link: flags.robot.chain.tip_link.clone(),
            tool,
            path_frame: frame_flag,
            path: flags.path.map(FsPath::to_path_buf),
            program: flags.program.map(FsPath::to_path_buf),
            ..CellOverrides::default()
        };
        let loaded = load_cell(cell_file, &overrides)?;
        if !opts.quiet {
            if let Some(tool) = &loaded.cell.tool_calibration {
                eprint!("{}", tool.summary());
            }
            for w in loaded.cell.warnings() {
                eprintln!("warning: {w}");
            }
        }
        let robot = loaded.cell.robot.clone();
        let start = match opts.start(&robot)? {
            Some(q) => Some(q),
            None => loaded.cell.start_joints.clone(),
        };
        let (path_file, program_file) = match &loaded.subject {
            Some(Subject::Path(p)) => (Some(p.clone()), None),
            Some(Subject::Program(p)) => (loaded.cross_check_path.clone(), Some(p.clone())),
            None => (None, None),
        };
        let inputs = loaded.inputs.clone();
        Ok(Setup {
            robot,
            has_tool: loaded.has_tool,
            inputs,
            path_file,
            program_file,
            start,
            path_frame: loaded.cell.path_frame,
            base_from_object: Some(loaded.cell.base_from_virtual),
            tool_axis_free: loaded.cell.tool_axis_free,
            w0: loaded.spec.w0,
        })
    }
}

/// The set-up without a cell: `--robot` (with the chain links and `tool`, the parsed
/// `--tool`) in the robot base frame; `frame_flag` (`--path-frame`) may not be `object`.
///
/// # Errors
/// No --robot, `--path-frame object`, a bad robot or --start-joints.
fn setup_without_cell(
    flags: Flags<'_>,
    opts: &CheckOptions,
    tool: Option<Isometry3<f64>>,
    frame_flag: Option<PathFrame>,
) -> Result<Setup> {
    let Some(robot_spec) = flags.robot.spec() else {
        bail!("give --robot or --cell");
    };
    if frame_flag == Some(PathFrame::Object) {
        bail!(
            "--path-frame object needs --cell: its base_from_object places the \
             work-object frame in the robot base frame"
        );
    }
    let mut robot = flags.robot.require()?;
    if let Some(t) = tool {
        robot = robot.with_tool(t)?;
    }
    let start = opts.start(&robot)?;
    let inputs = flags
        .path
        .into_iter()
        .chain(flags.program)
        .map(FsPath::to_path_buf)
        .chain([robot_spec.into()]);
    Ok(Setup {
        robot,
        has_tool: tool.is_some(),
        path_file: flags.path.map(FsPath::to_path_buf),
        program_file: flags.program.map(FsPath::to_path_buf),
        start,
        path_frame: PathFrame::Base,
        base_from_object: None,
        tool_axis_free: false,
        inputs: inputs.collect(),
        w0: None,
    })
}

impl Setup {
    /// Reads the path and puts it in the robot base frame (an object-frame path placed by the
    /// cell's `base_from_object`).
    ///
    /// # Errors
    /// No path file, or a bad one.
    pub(crate) fn read_base_path(&self, opts: &CheckOptions) -> Result<Path> {
        let Some(file) = &self.path_file else {
            bail!("no path: give --path (or `path` in the --cell file)");
        };
        let path = read_path(file, opts.units()?)?;
        Ok(match (self.path_frame, self.base_from_object) {
            (PathFrame::Object, Some(f)) => Path::new(
                path.waypoints
                    .iter()
                    .map(|w| Waypoint {
                        pose: f * w.pose,
                        joints: None,
                        ..w.clone()
                    })
                    .collect(),
            ),
            _ => path,
        })
    }
}

/// A path checked from its set-up: what `check` and `regenerate` print and write.
pub(crate) struct Checked {
    /// The set-up.
    pub setup: Setup,
    /// The check and regeneration (the chosen branch and every branch tried) and the
    /// tool-axis section.
    pub search: robocal::PathCheck,
    /// `report.json`.
    pub report: robocal_io::Report,
}

impl Checked {
    /// Reads the set-up's path into the base frame and checks it.
    ///
    /// # Errors
    /// As [`Setup::read_base_path`], bad check options, a failed check.
    pub(crate) fn from_setup(setup: Setup, opts: &CheckOptions) -> Result<Checked> {
        let params = opts.params(setup.w0, &setup.robot)?;
        let path = setup.read_base_path(opts)?;
        let (robot, start) = (&setup.robot, setup.start.as_deref());
        let source = setup
            .path_file
            .as_ref()
            .map_or_else(|| "the path".to_string(), |p| p.display().to_string());
        let search = super::check::run_check(
            robot,
            &path,
            &source,
            start,
            opts,
            &params,
            setup.tool_axis_free,
        )?;
        let report = super::check::report_of(&search, robot, start);
        Ok(Checked {
            setup,
            search,
            report,
        })
    }

    /// The summary lines: the verdict, and "no tool" when the flange follows the path.
    pub(crate) fn summary(&self) -> String {
        let mut text = self.report.summary();
        if !self.setup.has_tool {
            text.push_str("  no tool (the flange follows the path)\n");
        }
        text
    }
}
