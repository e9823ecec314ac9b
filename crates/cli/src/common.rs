//! Argument parsing shared by the subcommands: robots, joint lists, units, poses.

use anyhow::{Context, Result, bail};
use robocal_io::PathFrame;
use robocal_kinematics::{
    ChainSelection, Robot,
    nalgebra::{Isometry3, Point3},
    pose::{AngleUnit, LengthUnit, pose_from_xyzrpy},
    resolve_robot_with,
};

/// `--base-link` / `--tip-link`: which chain of a URDF tree is the robot.
#[derive(Debug, Clone, Default, clap::Args)]
pub(crate) struct ChainArgs {
    /// First link of the chain in a URDF (the robot base frame); default: the tree's root.
    #[arg(long)]
    pub base_link: Option<String>,
    /// Last link of the chain in a URDF (the flange); default: `tool0`/`flange` if present,
    /// else the only leaf (with several leaves the error lists them).
    #[arg(long)]
    pub tip_link: Option<String>,
}

impl ChainArgs {
    /// The selection these flags make.
    pub(crate) fn selection(&self) -> ChainSelection {
        ChainSelection {
            base_link: self.base_link.clone(),
            tip_link: self.tip_link.clone(),
        }
    }
}

/// `--robot` with `--base-link` / `--tip-link`: the robot model and its chain, declared here
/// once for every subcommand that takes a robot and loaded in one place ([`RobotArg::load`]).
/// Where a subcommand always needs the robot it says so with
/// `#[command(mut_arg("robot", |a| a.required(true)))]` (or `required_unless_present`), and a
/// help that differs is set the same way.
#[derive(Debug, Clone, Default, clap::Args)]
pub(crate) struct RobotArg {
    /// Robot: built-in name (indy7, ur5e, puma560, panda, kr6_r900, irb120, lrmate200id) or a
    /// .toml / .urdf model file.
    #[arg(long)]
    pub robot: Option<String>,
    #[command(flatten)]
    pub chain: ChainArgs,
}

impl RobotArg {
    /// The `--robot` value as given, if any.
    pub(crate) fn spec(&self) -> Option<&str> {
        self.robot.as_deref()
    }

    /// The robot on the chain the links select, if `--robot` was given.
    ///
    /// # Errors
    /// A model that cannot be loaded or a chain it does not have.
    pub(crate) fn load(&self) -> Result<Option<Robot>> {
        self.spec()
            .map(|spec| load_robot(spec, &self.chain))
            .transpose()
    }

    /// The robot, where the subcommand needs one (clap makes `--robot` required there).
    ///
    /// # Errors
    /// As [`RobotArg::load`]; `--robot is required` when it was not given.
    pub(crate) fn require(&self) -> Result<Robot> {
        self.load()?
            .ok_or_else(|| anyhow::anyhow!("--robot is required"))
    }
}

/// `--tool`: the tool (flange to TCP), declared here once for every subcommand that takes
/// one and parsed in one place ([`ToolArg::tool`]). A subcommand whose default differs says
/// so in its help (`#[command(mut_arg("tool", ...))]`).
#[derive(Debug, Clone, Default, clap::Args)]
pub(crate) struct ToolArg {
    /// Tool (flange to TCP) as x,y,z,u,v,w in mm and degrees.
    #[arg(long, allow_hyphen_values = true)]
    pub tool: Option<String>,
}

impl ToolArg {
    /// Whether `--tool` was given.
    pub(crate) fn is_given(&self) -> bool {
        self.tool.is_some()
    }

    /// The tool `flange_from_tcp` (x,y,z in mm, u,v,w in degrees, R = Rz(w) Ry(v) Rx(u)),
    /// `None` without `--tool`.
    ///
    /// # Errors
    /// Not six finite numbers (the error names `--tool` and the entry).
    pub(crate) fn tool(&self) -> Result<Option<Isometry3<f64>>> {
        self.tool
            .as_deref()
            .map(|t| parse_pose("--tool", t, LengthUnit::Mm, AngleUnit::Deg))
            .transpose()
    }
}

/// `--path-frame`: the frame a path's poses are given in, declared here once for every
/// subcommand that reads a path (`check`, `regenerate`, `calibrate`, `transform`; each says
/// its default in its help).
#[derive(Debug, Clone, Copy, Default, clap::Args)]
pub(crate) struct PathFrameArg {
    /// Frame of the path: base (robot base frame; the default, or the cell's `path_frame`) or
    /// object (the work object's frame, placed by the cell's `base_from_object`; needs --cell).
    #[arg(long, value_parser = path_frame_parser())]
    pub path_frame: Option<PathFrame>,
}

/// `--path-frame`: every [`PathFrame`].
fn path_frame_parser() -> impl clap::builder::TypedValueParser<Value = PathFrame> {
    use clap::builder::TypedValueParser as _;
    clap::builder::PossibleValuesParser::new(
        [PathFrame::Base, PathFrame::Object].map(PathFrame::as_str),
    )
    .try_map(|name| name.parse::<PathFrame>())
}

/// A built-in name (`indy7`, `ur5e`, `puma560`, `panda`) or a `.toml` / `.urdf` file, on the
/// chain `chain` selects: how every `--robot` value (and a cell's `robot`) is loaded.
fn load_robot(spec: &str, chain: &ChainArgs) -> Result<Robot> {
    resolve_robot_with(spec, &chain.selection()).with_context(|| format!("loading robot '{spec}'"))
}

/// `chain: base_link -> ... -> tool0` for summaries (empty when the model names no links).
pub(crate) fn chain_line(robot: &Robot) -> Option<String> {
    let links = robot.chain_links();
    (!links.is_empty()).then(|| format!("chain: {}", links.join(" -> ")))
}

/// Parses `a,b,c` into numbers, naming the argument and the position of a bad entry.
pub(crate) fn parse_list(arg: &str, text: &str) -> Result<Vec<f64>> {
    text.split(',')
        .enumerate()
        .map(|(i, s)| {
            let s = s.trim();
            let v: f64 = s
                .parse()
                .with_context(|| format!("{arg}: entry {} ('{s}') is not a number", i + 1))?;
            if !v.is_finite() {
                bail!("{arg}: entry {} is not finite", i + 1);
            }
            Ok(v)
        })
        .collect()
}

/// Joint values in the given unit converted to SI (rad for revolute, m for prismatic joints;
/// prismatic values follow `length_unit`); `arg` (the flag or file) names them in an error.
pub(crate) fn joints_to_si(
    arg: &str,
    robot: &Robot,
    values: &[f64],
    angle: AngleUnit,
    length: LengthUnit,
) -> Result<Vec<f64>> {
    if values.len() != robot.n_joints() {
        bail!(
            "{arg}: robot '{}' has {} joints, got {} values",
            robot.name(),
            robot.n_joints(),
            values.len()
        );
    }
    Ok(robot
        .joints()
        .iter()
        .zip(values)
        .map(|(j, v)| match j.kind {
            robocal_kinematics::JointKind::Revolute => v * angle.to_si_factor(),
            robocal_kinematics::JointKind::Prismatic => v * length.to_si_factor(),
        })
        .collect())
}

/// `x,y,z,u,v,w` in the given units (thesis RPY) to an isometry.
pub(crate) fn parse_pose(
    arg: &str,
    text: &str,
    length: LengthUnit,
    angle: AngleUnit,
) -> Result<Isometry3<f64>> {
    let v = parse_list(arg, text)?;
    if v.len() != 6 {
        bail!("{arg}: expected 6 numbers x,y,z,u,v,w, got {}", v.len());
    }
    let (l, a) = (length.to_si_factor(), angle.to_si_factor());
    Ok(pose_from_xyzrpy([
        v[0] * l,
        v[1] * l,
        v[2] * l,
        v[3] * a,
        v[4] * a,
        v[5] * a,
    ]))
}

/// Parses a length unit flag.
pub(crate) fn length_unit(text: &str) -> Result<LengthUnit> {
    Ok(text.parse()?)
}

/// Parses an angle unit flag.
pub(crate) fn angle_unit(text: &str) -> Result<AngleUnit> {
    Ok(text.parse()?)
}

/// The robot and joint vector that `fk` and `manip` take.
#[derive(Debug, clap::Args)]
#[command(mut_arg("robot", |a| a.required(true).help(
    "Robot: built-in name (indy7, ur5e, puma560, panda) or a .toml / .urdf model file"
)))]
pub(crate) struct RobotAtJoints {
    #[command(flatten)]
    pub robot: RobotArg,
    /// Joint values q1,...,qn (degrees unless --angle-unit rad; prismatic joints in mm, or m
    /// with --angle-unit rad).
    #[arg(long, allow_hyphen_values = true)]
    pub joints: String,
    /// Unit of the joint angles: deg or rad.
    #[arg(long, default_value = "deg")]
    pub angle_unit: String,
}

impl RobotAtJoints {
    /// The robot and the joint vector in SI.
    pub(crate) fn load(&self) -> Result<(Robot, Vec<f64>)> {
        let robot = self.robot.require()?;
        let angle = angle_unit(&self.angle_unit)?;
        let length = if angle == AngleUnit::Rad {
            LengthUnit::M
        } else {
            LengthUnit::Mm
        };
        let q = joints_to_si(
            "--joints",
            &robot,
            &parse_list("--joints", &self.joints)?,
            angle,
            length,
        )?;
        Ok((robot, q))
    }
}

/// How many times the robot's reach (`Robot::reach_bound_m`) a waypoint may lie from the base
/// before the tool warns that the path's units are probably wrong.
pub(crate) const FAR_WAYPOINT_FACTOR: f64 = 2.0;

/// The warning for waypoints (their positions in the frame FK works in) that lie more than
/// [`FAR_WAYPOINT_FACTOR`] times the robot's reach from its base, e.g. a path in millimetres
/// read as metres; `None` when every waypoint is within that distance. Waypoints are counted
/// from 1 in the order of `source`.
pub(crate) fn beyond_reach_warning(
    robot: &Robot,
    positions: impl IntoIterator<Item = Point3<f64>>,
    source: &str,
) -> Option<String> {
    let reach = robot.reach_bound_m();
    if !reach.is_finite() {
        return None;
    }
    let base = Point3::from(robot.base().translation.vector);
    let limit = FAR_WAYPOINT_FACTOR * reach;
    let mut far = 0usize;
    let mut farthest: Option<(usize, f64)> = None;
    for (k, p) in positions.into_iter().enumerate() {
        let d = (p - base).norm();
        // A NaN distance (never from a parser) counts as far, so it is not silently skipped.
        if d.is_nan() || d > limit {
            far += 1;
            if farthest.is_none_or(|(_, best)| d > best || d.is_nan()) {
                farthest = Some((k + 1, d));
            }
        }
    }
    let (k, d) = farthest?;
    Some(format!(
        "{source}: {far} waypoint(s) lie more than {FAR_WAYPOINT_FACTOR} times the reach of \
         {} ({:.0} mm) from its base; the farthest, waypoint {k}, is {:.6e} mm away. Are the \
         path's units right (--length-unit, the cell's length_unit)?",
        robot.name(),
        reach * 1e3,
        d * 1e3,
    ))
}

/// Prints [`beyond_reach_warning`] to stderr (`warning: ...`), if there is one.
pub(crate) fn warn_beyond_reach(
    robot: &Robot,
    positions: impl IntoIterator<Item = Point3<f64>>,
    source: &str,
) {
    if let Some(w) = beyond_reach_warning(robot, positions, source) {
        eprintln!("warning: {w}");
    }
}

/// Checks `--out` before any work (`robocal_io::check_output`): a file output that is not a
/// directory, a directory output that can be replaced, and neither overwriting one of
/// `inputs`. Inputs that name no file (a built-in robot name) are skipped.
pub(crate) fn check_out<P: AsRef<std::path::Path>>(
    out: &std::path::Path,
    kind: robocal_io::OutputKind,
    inputs: &[P],
) -> Result<()> {
    let inputs: Vec<&std::path::Path> = inputs.iter().map(AsRef::as_ref).collect();
    Ok(robocal_io::check_output(out, kind, &[], &inputs)?)
}

/// The files a `NAME=FILE` list (`--frame`) names.
pub(crate) fn named_files(specs: &[String]) -> Vec<std::path::PathBuf> {
    specs
        .iter()
        .filter_map(|s| s.split_once('=').map(|(_, f)| f.trim().into()))
        .collect()
}
