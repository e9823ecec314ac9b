//! A cell file plus the caller's overrides, resolved once: the robot (chain and tool), the
//! CAD work object, the start joints, the files it names (relative to the cell file) and what
//! is to be checked or calibrated (the program when the cell names one, else the path).

use std::path::{Path as FsPath, PathBuf};

use nalgebra::Isometry3;
use robocal_io::{CellSpec, parse_tcp_poses_csv, read_text};
use robocal_kinematics::{ChainSelection, resolve_robot_with};
use robocal_programs::Mode;

use robocal_registration::TcpMethod;

use crate::tcp::{CellTool, calibrate_tool};
use crate::{Cell, Error, PathFrame, Result};

/// What the caller gives beside (and instead of) the cell file's fields; `None` keeps the
/// cell's.
#[derive(Debug, Clone, Default)]
pub struct CellOverrides {
    /// The robot (built-in name or model file), instead of the cell's `robot`.
    pub robot: Option<String>,
    /// First link of a URDF chain (`base_link`).
    pub base_link: Option<String>,
    /// Last link of a URDF chain (`tip_link`).
    pub tip_link: Option<String>,
    /// The tool (flange to TCP), instead of the cell's `tool`.
    pub tool: Option<Isometry3<f64>>,
    /// The frame of the path (`path_frame`).
    pub path_frame: Option<PathFrame>,
    /// The point pairs file (`pairs`).
    pub pairs: Option<PathBuf>,
    /// A path CSV to check instead of the cell's program or path.
    pub path: Option<PathBuf>,
    /// A robot program to check instead of the cell's program or path.
    pub program: Option<PathBuf>,
    /// How the program is corrected (`mode`).
    pub mode: Option<Mode>,
}

/// What a run checks or calibrates.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Subject {
    /// A path CSV.
    Path(PathBuf),
    /// A robot program (main file; a KRL `.dat` is found beside its `.src`).
    Program(PathBuf),
}

/// A cell file resolved with its overrides.
#[derive(Debug, Clone)]
pub struct LoadedCell {
    /// The cell file as given (for messages).
    pub source: String,
    /// The parsed file.
    pub spec: CellSpec,
    /// The cell: robot with its tool, CAD work object, start joints (SI), method, frame.
    pub cell: Cell,
    /// A tool was given (by the cell's `tool` or `[tcp]`, or an override); without one the
    /// flange follows the path.
    pub has_tool: bool,
    /// The `[tcp]` section's poses file, resolved against the cell's folder, if any (the
    /// calibration itself is [`Cell::tool_calibration`]).
    pub tcp_poses: Option<PathBuf>,
    /// The point pairs file, resolved against the cell's folder.
    pub pairs: Option<PathBuf>,
    /// What to check: an overriding path or program, else the cell's program, else its path.
    pub subject: Option<Subject>,
    /// The cell's path CSV (resolved) when the subject is its program: the same motions as a
    /// path, kept as a cross-check.
    pub cross_check_path: Option<PathBuf>,
    /// The correction mode (override, else the cell's `mode`, else targets).
    pub mode: Mode,
    /// Every file the cell reads or names: the cell file, the robot model (when a file), the
    /// pairs, the path and the program; an output must never overwrite one of them.
    pub inputs: Vec<PathBuf>,
}

/// The warnings of [`crate::tiplink`] for a URDF robot (`robot_spec` a `.urdf` file):
/// a chain ending at `flange` beside a turned `tool0`, a stated `tool` that reads as relative
/// to another link on the tip's body.
fn tip_link_warnings(
    robot_spec: &str,
    robot: &robocal_kinematics::Robot,
    stated_tool: Option<Isometry3<f64>>,
) -> Result<Vec<String>> {
    let Some(tip) = crate::tiplink::tip_link(robot) else {
        return Ok(Vec::new());
    };
    if !robot_spec.ends_with(".urdf") {
        return Ok(Vec::new());
    }
    let text = read_text(FsPath::new(robot_spec))?;
    let attached = robocal_kinematics::rigidly_attached_links(&text, tip)?;
    let mut out = Vec::new();
    out.extend(crate::tiplink::flange_instead_of_tool0(robot, &attached));
    if let Some(tool) = stated_tool {
        out.extend(crate::tiplink::tool_in_other_frame(robot, &attached, &tool));
    }
    Ok(out)
}

/// Reads `file` and resolves it with `overrides` (see [`LoadedCell`]). Robot model files
/// and every file the cell names are relative to the cell file's folder.
///
/// The tool is resolved here, once, for every use of the cell: the override's, else the
/// tool calibrated from the `[tcp]` section's poses with the cell's robot (its flange poses
/// by the robot's forward kinematics; see [`crate::tcp`]), else the cell's `tool`, else none.
/// With `[tcp]`, [`Cell::tool_calibration`] keeps the calibration, the stated and the
/// overriding tool and which one is used.
///
/// # Errors
/// [`Error::Io`] for an unreadable or malformed cell or poses file, [`Error::Kinematics`] for
/// a robot that cannot be loaded or a bad tool, [`Error::Cell`] for start joints that do not
/// fit the robot or an unknown `mode`, [`Error::ToolCalibration`] for `[tcp]` poses that
/// cannot determine the TCP.
pub fn load_cell(file: &FsPath, overrides: &CellOverrides) -> Result<LoadedCell> {
    let source = file.display().to_string();
    let spec = CellSpec::parse(&read_text(file)?, &source)?;
    let dir = file.parent().unwrap_or(FsPath::new("."));
    let robot_spec = match &overrides.robot {
        Some(r) => r.clone(),
        None if spec.robot.ends_with(".toml") || spec.robot.ends_with(".urdf") => {
            dir.join(&spec.robot).display().to_string()
        }
        None => spec.robot.clone(),
    };
    let selection = ChainSelection {
        base_link: overrides.base_link.clone().or(spec.base_link.clone()),
        tip_link: overrides.tip_link.clone().or(spec.tip_link.clone()),
    };
    let robot = resolve_robot_with(&robot_spec, &selection)?;
    let cell = Cell::from_spec(&spec, robot, &source)?;
    let tcp_poses = spec.tcp.as_ref().map(|t| dir.join(&t.poses));
    let mut cell = with_cell_tool(cell, &spec, overrides.tool, tcp_poses.as_deref())?;
    if let Some(f) = overrides.path_frame {
        cell.path_frame = f;
    }
    let has_tool = overrides.tool.is_some() || spec.tool.is_some() || spec.tcp.is_some();
    cell.model_warnings =
        tip_link_warnings(&robot_spec, &cell.robot, overrides.tool.or(spec.tool))?;
    let mode = correction_mode(overrides.mode, spec.mode.as_deref(), &source)?;
    let in_dir = |p: &Option<String>| p.as_ref().map(|p| dir.join(p));
    let (subject, cross_check_path) =
        subject_of(overrides, in_dir(&spec.program), in_dir(&spec.path));
    let pairs = overrides.pairs.clone().or_else(|| in_dir(&spec.pairs));
    let mut inputs = vec![file.to_path_buf(), PathBuf::from(&robot_spec)];
    inputs.extend(
        pairs
            .iter()
            .chain(&cross_check_path)
            .chain(&tcp_poses)
            .cloned(),
    );
    inputs.extend(match &subject {
        Some(Subject::Path(p) | Subject::Program(p)) => Some(p.clone()),
        None => None,
    });
    Ok(LoadedCell {
        source,
        spec,
        cell,
        has_tool,
        tcp_poses,
        pairs,
        subject,
        cross_check_path,
        mode,
        inputs,
    })
}

/// `cell` with the cell's tool applied to its robot: calibrated from the `[tcp]` section's poses
/// (`tcp_poses`, resolved) when the cell has one, keeping the calibration, the stated and the
/// `overriding` tool in [`Cell::tool_calibration`]; else the `overriding` tool, if given
/// ([`Cell::from_spec`] has applied the stated one).
fn with_cell_tool(
    mut cell: Cell,
    spec: &CellSpec,
    overriding: Option<Isometry3<f64>>,
    tcp_poses: Option<&FsPath>,
) -> Result<Cell> {
    if let (Some(tcp), Some(poses_file)) = (&spec.tcp, tcp_poses) {
        let name = poses_file.display().to_string();
        let poses = parse_tcp_poses_csv(&read_text(poses_file)?, tcp.angle_unit, &name)?;
        // The 4-point method keeps an orientation: the section's, else the stated tool's.
        let method = tcp
            .method
            .unwrap_or_else(|| TcpMethod::from_roles(poses.rows.iter().map(|r| r.role)));
        let orientation = match method {
            TcpMethod::FourPoint => tcp.orientation.or(spec.tool.map(|t| t.rotation)),
            _ => tcp.orientation,
        };
        let calibration = calibrate_tool(
            &poses,
            Some(&cell.robot),
            Some(method),
            orientation,
            &robocal_registration::TcpOptions::default(),
        )?;
        let tool = CellTool::new(calibration, spec.tool, overriding);
        cell.robot = cell.robot.with_tool(tool.tool())?;
        cell.tool_calibration = Some(tool);
    } else if let Some(t) = overriding {
        cell.robot = cell.robot.with_tool(t)?;
    }
    Ok(cell)
}

/// The correction mode: the override, else the cell's `mode` (`text`; an unknown name is
/// [`Error::Cell`] naming `source`), else targets.
fn correction_mode(overriding: Option<Mode>, text: Option<&str>, source: &str) -> Result<Mode> {
    Ok(match (overriding, text) {
        (Some(m), _) => m,
        (None, Some(text)) => text.parse().map_err(|_| Error::Cell {
            source_name: source.to_string(),
            field: "mode".into(),
            reason: format!(
                "unknown mode '{text}' (known: {})",
                Mode::ALL.map(Mode::as_str).join(", ")
            ),
        })?,
        (None, None) => Mode::Targets,
    })
}

/// What to check and the cross-check path: an overriding path or program, else the cell's
/// program (with the cell's path beside it as the cross-check), else the cell's path.
fn subject_of(
    overrides: &CellOverrides,
    cell_program: Option<PathBuf>,
    cell_path: Option<PathBuf>,
) -> (Option<Subject>, Option<PathBuf>) {
    match (&overrides.path, &overrides.program) {
        (Some(p), _) => (Some(Subject::Path(p.clone())), None),
        (None, Some(p)) => (Some(Subject::Program(p.clone())), None),
        (None, None) => match (cell_program, cell_path) {
            (Some(prog), path) => (Some(Subject::Program(prog)), path),
            (None, Some(path)) => (Some(Subject::Path(path)), None),
            (None, None) => (None, None),
        },
    }
}
