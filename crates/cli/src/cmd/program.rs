//! `robocal program`: robot programs (URScript, KUKA KRL, ABB RAPID, Fanuc LS) in, corrected
//! programs out.
//!
//! - `show`: the motions, frames, tools and the lines not understood (a table, or `--json`).
//! - `transform`: applies a base-frame correction `C` (real = C * virtual) to the program and
//!   writes the corrected file(s) under their original names into `--out DIR`, all or nothing.
//! - `convert`: exports the motions as a path CSV in the robot base frame (`--to csv`).
//!
//! Also the flags `check --program` and `calibrate` share (`--frame`); the program use cases
//! themselves (the program as a path, its check and calibration) are the facade's
//! (`robocal::program`).

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow, bail};
use robocal_io::{OutputSet, TransformFrames, write_file_atomic};
use robocal_kinematics::{
    Robot,
    nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion},
    pose::xyzrpy_from_pose,
};
use robocal_programs::{
    Corrected, CorrectionInput, CorrectionOptions, DialectRef, GivenPose, Mode, PathMotion,
    Program, ProgramJson, Scope, Target, Verdict, base_path, check_given_poses,
    correct_taking_motions, dialect_by_name, load_program, to_csv,
};

use crate::common::{RobotArg, ToolArg, check_out};

/// Arc sampling step of circular motions in exported paths, m.
pub(crate) const ARC_STEP_M: f64 = 0.001;

/// Arguments of `robocal program`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    #[command(subcommand)]
    command: ProgramCommand,
}

#[derive(Debug, clap::Subcommand)]
enum ProgramCommand {
    /// The motions of a program (file:line, move, target, frame, tool) and the lines not
    /// understood.
    Show(ShowArgs),
    /// Apply a base-frame correction C (real = C * virtual) and write the corrected program.
    Transform(TransformArgs),
    /// Export the motions (csv: a path in the robot base frame, mm and deg).
    Convert(ConvertArgs),
}

/// The names `--dialect` (and with `csv`, `--to`) accept: every dialect's name with its
/// aliases, from the registry, so clap lists them in the error and in `--help`.
fn dialect_names(with_csv: bool) -> clap::builder::PossibleValuesParser {
    let mut names: Vec<clap::builder::PossibleValue> = Vec::new();
    if with_csv {
        names.push(clap::builder::PossibleValue::new("csv"));
    }
    for d in robocal_programs::all_dialects() {
        names
            .push(clap::builder::PossibleValue::new(d.name()).aliases(d.aliases().iter().copied()));
    }
    clap::builder::PossibleValuesParser::new(names)
}

/// `--dialect`: a dialect's name or one of its aliases, parsed to the dialect.
pub(crate) fn dialect_parser() -> impl clap::builder::TypedValueParser<Value = DialectRef> {
    use clap::builder::TypedValueParser as _;
    dialect_names(false).try_map(|name| name.parse::<DialectRef>())
}

/// What `program convert --to` writes: a path CSV, or a neutral export in a dialect.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ConvertTarget {
    /// A path CSV in the robot base frame.
    Csv,
    /// A neutral export in this dialect ([`robocal_programs::export()`]).
    Dialect(DialectRef),
}

/// `--to`: `csv` or a dialect's name or alias.
fn target_parser() -> impl clap::builder::TypedValueParser<Value = ConvertTarget> {
    use clap::builder::TypedValueParser as _;
    dialect_names(true).try_map(|name| {
        if name.trim().eq_ignore_ascii_case("csv") {
            Ok(ConvertTarget::Csv)
        } else {
            name.parse::<DialectRef>().map(ConvertTarget::Dialect)
        }
    })
}

/// The program file and its dialect.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct ProgramArg {
    /// Program file: .script/.urscript (URScript), .src (KUKA KRL, with its .dat beside it),
    /// .mod/.modx/.prg (ABB RAPID), .ls (Fanuc), .jbi (Yaskawa INFORM).
    #[arg(long)]
    pub program: PathBuf,
    /// Dialect (urscript, krl, rapid, fanuc-ls, inform); default: from the extension, else the
    /// content.
    #[arg(long, value_parser = dialect_parser(), ignore_case = true)]
    pub dialect: Option<DialectRef>,
}

impl ProgramArg {
    /// Loads and parses the program.
    pub(crate) fn load(&self) -> Result<Program> {
        Ok(load_program(&self.program, self.dialect)?)
    }
}

/// Robot options for programs with joint targets.
#[derive(Debug, Clone, clap::Args)]
#[command(mut_arg("tool", |a| a.help(
    "Tool (flange to TCP) x,y,z,u,v,w in mm and degrees (R = Rz(w) Ry(v) Rx(u)); default: the tool the program declares"
)))]
#[command(mut_arg("base_link", |a| a.help("URDF link the chain starts at")))]
#[command(mut_arg("tip_link", |a| a.help("URDF link the chain ends at")))]
#[command(mut_arg("robot", |a| a.help(
    "Robot: built-in name (indy7, ur5e, puma560, panda) or a .toml / .urdf model file; needed \
     for joint targets"
)))]
pub(crate) struct ProgramRobot {
    #[command(flatten)]
    pub robot: RobotArg,
    #[command(flatten)]
    pub tool: ToolArg,
    #[command(flatten)]
    pub frames: FrameArgs,
}

/// `--frame NAME=FILE.json`: the frames a program uses but does not define, declared here
/// once for the program commands, `check --program` and `calibrate` (each with its own help)
/// and read in one place ([`FrameArgs::frame_map`]).
#[derive(Debug, Clone, Default, clap::Args)]
pub(crate) struct FrameArgs {
    /// A frame the program uses but does not define: NAME=FILE.json (base_from_frame, the
    /// `{"matrix": [[4x4]]}` metre JSON; NAME as `program show` prints it). Repeatable.
    #[arg(long = "frame")]
    pub frames: Vec<String>,
}

impl ProgramRobot {
    /// The robot (with the tool: `--tool`, else the program's single declared tool), if given.
    pub(crate) fn robot(&self, program: &Program) -> Result<Option<Robot>> {
        let Some(robot) = self.robot.load()? else {
            return Ok(None);
        };
        let tool = match self.tool.tool()? {
            Some(t) => Some(t),
            None => program_tool(program)?,
        };
        Ok(Some(match tool {
            Some(t) => robot.with_tool(t)?,
            None => robot,
        }))
    }

    /// The `--frame` map.
    pub(crate) fn frame_map(&self) -> Result<HashMap<String, Isometry3<f64>>> {
        self.frames.frame_map()
    }
}

impl FrameArgs {
    /// The frames by name (`base_from_frame`), each read from its file.
    ///
    /// # Errors
    /// An entry that is not NAME=FILE.json, a file that cannot be read or is not a rigid
    /// `base_from_object` transform.
    pub(crate) fn frame_map(&self) -> Result<HashMap<String, Isometry3<f64>>> {
        let mut map = HashMap::new();
        for spec in &self.frames {
            let (name, file) = spec
                .split_once('=')
                .ok_or_else(|| anyhow!("--frame '{spec}': expected NAME=FILE.json"))?;
            let pose = read_rigid_json(
                Path::new(file.trim()),
                &[TransformFrames::BASE_FROM_OBJECT],
                &format!("--frame {name}"),
            )?;
            map.insert(name.trim().to_string(), pose);
        }
        Ok(map)
    }

    /// Refuses `--frame` for a run that checks a path, not a program: a frame file would
    /// otherwise be read and silently change nothing.
    ///
    /// # Errors
    /// When `--frame` is given and the run has no program.
    pub(crate) fn refuse_without_program(&self) -> Result<()> {
        match self.frames.first() {
            Some(first) => bail!(
                "--frame {first}: --frame names a frame of a robot program (--program or the \
                 cell's `program`), and this run checks a path; a path's frame is given by \
                 --path-frame or the cell's base_from_object"
            ),
            None => Ok(()),
        }
    }
}

/// Warnings for `--frame` names that change nothing: a name no motion of the program uses (a
/// typo, or the frame of another program), or a frame the program declares itself (its
/// declaration is used and the file ignored). Each says the likely cause and the fix.
pub(crate) fn unused_frame_warnings(
    program: &Program,
    frames: &HashMap<String, Isometry3<f64>>,
) -> Vec<String> {
    let used = program.used_frames();
    let mut names: Vec<&String> = frames.keys().collect();
    names.sort();
    let mut out = Vec::new();
    for name in names {
        match used.iter().find(|f| &f.name == name) {
            None => {
                let list: Vec<&str> = used.iter().map(|f| f.name.as_str()).collect();
                out.push(format!(
                    "--frame {name}: no motion of the program uses a frame of that name (it uses: {}). Likely cause: a typo, or the frame of another program. Fix: give the name as `robocal program show` prints it",
                    if list.is_empty() {
                        "none".to_string()
                    } else {
                        list.join(", ")
                    }
                ));
            }
            Some(f) if f.decl.is_some() => out.push(format!(
                "--frame {name}: the program declares this frame itself, and its declaration is used; the file given is ignored. Fix: leave out --frame {name}, or remove the declaration from the program"
            )),
            Some(_) => {}
        }
    }
    out
}

/// Prints [`unused_frame_warnings`] to stderr.
pub(crate) fn warn_unused_frames(program: &Program, frames: &HashMap<String, Isometry3<f64>>) {
    for w in unused_frame_warnings(program, frames) {
        eprintln!("warning: {w}");
    }
}

/// The tool the program's motions use: `None` when no motion names a declared tool; an error
/// when they use different declared tools (give `--tool`).
pub(crate) fn program_tool(program: &Program) -> Result<Option<Isometry3<f64>>> {
    // A Fanuc tool `UT n` lives in the controller's tool table: its value is not in the LS
    // file, and the flange would be checked instead. `UT 0` is the faceplate itself.
    if let Some((m, t)) = program.motions.iter().find_map(|m| {
        m.tool
            .as_ref()
            .filter(|t| program.dialect.name() == "fanuc-ls" && t.decl.is_none() && t.name != "UT0")
            .map(|t| (m, t))
    }) {
        let at = program.motion_location(m);
        bail!(
            "{}:{}: the motion uses tool '{}', whose value the program does not hold (it is in \
             the controller's tool table); give it with --tool x,y,z,u,v,w (mm, deg), or \
             --tool 0,0,0,0,0,0 for the flange",
            at.file,
            at.line,
            t.name
        );
    }
    let mut found: Option<(usize, &str)> = None;
    for m in &program.motions {
        if let Some(t) = &m.tool
            && let Some(d) = t.decl
        {
            match found {
                None => found = Some((d, &t.name)),
                Some((prev, name)) if prev != d => bail!(
                    "the program uses more than one tool ('{name}' and '{}', line {}); \
                     give --tool",
                    t.name,
                    m.line
                ),
                Some(_) => {}
            }
        }
    }
    Ok(found.and_then(|(d, _)| program.tools.get(d).map(|t| t.pose)))
}

/// Reads a rigid transform file (`{"frames": .., "matrix": [[4x4]]}`, translation in metres)
/// that must map one of `fits` (an undeclared `{"matrix": ..}` is accepted); `purpose` names
/// the flag in messages. The rotation part must be orthonormal to 1e-6.
pub(crate) fn read_rigid_json(
    path: &Path,
    fits: &[TransformFrames],
    purpose: &str,
) -> Result<Isometry3<f64>> {
    let file = super::register::read_transform(path)?;
    file.require(fits, purpose, true)?;
    let m = file.matrix;
    let rows: [[f64; 4]; 4] = std::array::from_fn(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)], m[(r, 3)]]);
    rigid_from_rows(&rows).with_context(|| format!("{purpose} {}", path.display()))
}

/// `--transform`: the base-frame correction C.
pub(crate) fn read_correction(path: &Path) -> Result<Isometry3<f64>> {
    read_rigid_json(
        path,
        &[TransformFrames::BASE_CORRECTION],
        "--transform (a base-frame correction, real = C * virtual)",
    )
}

/// A rigid transform from the rows of a 4x4 matrix (translation in metres): the last row must
/// be `0, 0, 0, 1` and the rotation part orthonormal to 1e-6.
pub(crate) fn rigid_from_rows(m: &[[f64; 4]; 4]) -> Result<Isometry3<f64>> {
    let bottom = [0.0, 0.0, 0.0, 1.0];
    if m[3].iter().zip(bottom).any(|(a, b)| (a - b).abs() > 1e-9) {
        bail!("matrix row 4 must be 0, 0, 0, 1");
    }
    let rot = Matrix3::new(
        m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
    );
    let err = (rot.transpose() * rot - Matrix3::identity()).abs().max();
    if err.is_nan() || err > 1e-6 || rot.determinant() <= 0.0 {
        bail!(
            "the rotation part is not a rotation (orthonormality error {err:.2e}); a frame \
             correction must be rigid"
        );
    }
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&rot));
    Ok(Isometry3::from_parts(
        Translation3::new(m[0][3], m[1][3], m[2][3]),
        q,
    ))
}

/// `--notation abb|kuka|ur|fanuc`: the pose in that controller's notation.
pub(crate) fn notation(name: &str, pose: &Isometry3<f64>) -> Result<String> {
    let d = dialect_by_name(name).map_err(|e| anyhow!("--notation: {e}"))?;
    Ok(d.notation(pose))
}

/// Runs `robocal program`.
pub(crate) fn run(args: Args) -> Result<ExitCode> {
    match args.command {
        ProgramCommand::Show(a) => show(a),
        ProgramCommand::Transform(a) => transform(a),
        ProgramCommand::Convert(a) => convert(a),
    }
}

/// Arguments of `robocal program show`.
#[derive(Debug, clap::Args)]
struct ShowArgs {
    #[command(flatten)]
    program: ProgramArg,
    /// Print the parsed program as JSON (SI units: metres, quaternions w,x,y,z, radians).
    #[arg(long)]
    json: bool,
}

fn show(args: ShowArgs) -> Result<ExitCode> {
    let program = args.program.load()?;
    if args.json {
        outln!(
            "{}",
            serde_json::to_string_pretty(&ProgramJson::new(&program))?
        )?;
        return Ok(ExitCode::SUCCESS);
    }
    // Written as it is built: the table of a 100,000-motion program is some 15 MB of text.
    crate::stdout::write_with(|out| write_show_table(&program, out))?;
    Ok(ExitCode::SUCCESS)
}

fn pose_text(p: &Isometry3<f64>) -> String {
    let v = xyzrpy_from_pose(p);
    format!(
        "x {:.3} y {:.3} z {:.3} mm, u {:.4} v {:.4} w {:.4} deg",
        v[0] * 1e3,
        v[1] * 1e3,
        v[2] * 1e3,
        v[3].to_degrees(),
        v[4].to_degrees(),
        v[5].to_degrees()
    )
}

fn target_text(t: &Target) -> String {
    match t {
        Target::Cartesian(c) => pose_text(&c.pose),
        Target::Joints(j) => {
            let v: Vec<String> = j
                .joints
                .iter()
                .map(|q| format!("{:.4}", q.to_degrees()))
                .collect();
            format!("joints [{}] deg", v.join(", "))
        }
        Target::Unknown(text) => format!("not stated ({text})"),
    }
}

/// The table `program show` prints, written to `w` line by line.
fn write_show_table(program: &Program, w: &mut dyn std::io::Write) -> std::io::Result<()> {
    let name = |i: usize| program.files.get(i).map_or("", |f| f.name.as_str());
    let files: Vec<&str> = program.files.iter().map(|f| f.name.as_str()).collect();
    writeln!(
        w,
        "{} program: {} ({} motions); targets in their frame, R = Rz(w) Ry(v) Rx(u)",
        program.dialect,
        files.join(" + "),
        program.motions.len()
    )?;
    writeln!(
        w,
        "{:<24} {:<9} {:<16} {:<16} target",
        "line", "move", "frame", "tool"
    )?;
    for m in &program.motions {
        let loc = format!("{}:{}", name(m.file), m.line);
        let frame = m.frame.as_ref().map_or("base", |f| f.name.as_str());
        let tool = m.tool.as_ref().map_or("-", |f| f.name.as_str());
        let mut target = target_text(&m.target);
        if let Some(via) = &m.via {
            target = format!("{target}; via {}", target_text(via));
        }
        writeln!(
            w,
            "{loc:<24} {:<9} {frame:<16} {tool:<16} {target}",
            m.kind.as_str()
        )?;
    }
    for (title, decls) in [("frames", &program.frames), ("tools", &program.tools)] {
        if decls.is_empty() {
            continue;
        }
        writeln!(w, "{title} declared:")?;
        for d in decls {
            writeln!(
                w,
                "  {:<16} {}:{}  {}",
                d.name,
                name(d.file),
                d.line,
                pose_text(&d.pose)
            )?;
        }
    }
    if !program.not_understood.is_empty() {
        writeln!(w, "not understood (passed through unchanged):")?;
        for n in &program.not_understood {
            writeln!(w, "  {}:{}: {}", name(n.file), n.line, n.text.trim_end())?;
        }
    }
    Ok(())
}

/// Arguments of `robocal program transform`.
#[derive(Debug, clap::Args)]
struct TransformArgs {
    #[command(flatten)]
    program: ProgramArg,
    /// Base-frame correction C, real = C * virtual: `{"matrix": [[4x4]]}`, metres (as
    /// `compose --out` and `register --json` write it).
    #[arg(long)]
    transform: PathBuf,
    /// targets: move every target (F^-1 * C * F * target, joint targets re-solved by IK);
    /// frame: change only the frame declarations the targets use (to C * F).
    #[arg(long, default_value = "targets", value_parser = super::check::mode_parser())]
    mode: Mode,
    #[command(flatten)]
    robot: ProgramRobot,
    /// Which motions move: work-object (only the motions in the registered work object's
    /// frame, and the joint targets between them; homes and other frames stay byte-identical)
    /// or all (every motion; an undefined frame or a joint target without --robot is an error).
    #[arg(long, default_value = "work-object", value_parser = super::check::scope_parser())]
    scope: Scope,
    /// The registered work object's frame as the program names it (rdkWObj, UF1,
    /// `BASE_DATA[1]`, $BASE; base for the robot base frame); default: the program's one frame
    /// other than the robot base.
    #[arg(long)]
    work_object: Option<String>,
    /// Use the --frame and --tool values even where the program declares a different value
    /// (by default that is an error naming both).
    #[arg(long)]
    prefer_given: bool,
    /// Print the result as JSON on stdout (`motions`: one verdict per motion in file order).
    #[arg(long)]
    json: bool,
    /// Directory the corrected file(s) are written into, under their original names, all or
    /// nothing.
    #[arg(long)]
    out: PathBuf,
}

/// Every file a program command reads: the program's files (a KRL `.dat` too), the robot
/// model, the `--frame` files and the correction.
fn program_inputs(
    program: &Program,
    arg: &ProgramArg,
    robot: &ProgramRobot,
    transform: Option<&Path>,
) -> Vec<PathBuf> {
    let mut inputs: Vec<PathBuf> = vec![arg.program.clone()];
    inputs.extend(program.files.iter().map(|f| f.name.clone().into()));
    inputs.extend(robot.robot.spec().into_iter().map(Into::into));
    inputs.extend(crate::common::named_files(&robot.frames.frames));
    inputs.extend(transform.map(Path::to_path_buf));
    inputs
}

/// Exit code of `program transform` when a motion in scope is not corrected exactly.
pub(crate) const EXIT_PARTLY_CORRECTED: u8 = 4;

/// `motions` (one verdict per motion), `verdict_counts`, `fully_corrected` and `work_object`
/// of a correction: [`robocal::program::verdicts_json`].
pub(crate) fn verdicts_json(corrected: &Corrected) -> serde_json::Value {
    robocal::program::verdicts_json(corrected)
}

/// The terminal lines on the verdicts: the motions not corrected first (file:line, target,
/// reason), then the count of each verdict.
pub(crate) fn verdict_summary(corrected: &Corrected) -> String {
    let mut out = String::new();
    let missed: Vec<_> = corrected.not_corrected().collect();
    if !missed.is_empty() {
        let _ = writeln!(
            out,
            "PROGRAM PARTLY CORRECTED: {} motion(s) in scope are not corrected exactly (their \
             lines are unchanged):",
            missed.len()
        );
        for m in missed {
            let name = if m.name.is_empty() {
                "inline target"
            } else {
                m.name.as_str()
            };
            let _ = writeln!(
                out,
                "  {}:{} {} ({}): {}",
                m.file, m.line, name, m.kind, m.reason
            );
        }
    }
    let counts: Vec<String> = Verdict::ALL
        .iter()
        .map(|v| format!("{} {}", corrected.count(*v), v.as_str()))
        .collect();
    let _ = writeln!(
        out,
        "motions: {} ({}); work object: {}",
        corrected.motions.len(),
        counts.join(", "),
        corrected.work_object.as_deref().unwrap_or("all motions")
    );
    out
}

fn has_joint_targets(program: &Program) -> Option<usize> {
    program.motions.iter().find_map(|m| {
        let joint =
            matches!(m.target, Target::Joints(_)) || matches!(m.via, Some(Target::Joints(_)));
        joint.then_some(m.line)
    })
}

/// Runs `robocal program transform`: corrects the program, writes the corrected file(s)
/// into `--out` and prints the verdicts.
fn transform(args: TransformArgs) -> Result<ExitCode> {
    let mut program = args.program.load()?;
    check_out(
        &args.out,
        robocal_io::OutputKind::Directory,
        &program_inputs(&program, &args.program, &args.robot, Some(&args.transform)),
    )?;
    let (mode, scope) = (args.mode, args.scope);
    let c = read_correction(&args.transform)?;
    let frames = args.robot.frame_map()?;
    warn_unused_frames(&program, &frames);
    let robot = args.robot.robot(&program)?;
    if scope == Scope::All
        && mode == Mode::Targets
        && robot.is_none()
        && let Some(line) = has_joint_targets(&program)
    {
        bail!(
            "{}:{line}: the program has joint targets; give --robot (and --tool, --base-link, \
             --tip-link as needed) to re-solve them",
            program.files.first().map_or("", |f| f.name.as_str())
        );
    }
    if !args.prefer_given {
        check_given(&program, &frames, &args.robot.tool)?;
    }
    let input = CorrectionInput {
        correction: &c,
        frames: &frames,
        robot: robot.as_ref(),
    };
    // The summary prints each corrected frame declaration; the motions that name them are
    // taken out of the program by the correction.
    let frames_used = declared_frames_used(&program);
    let options = CorrectionOptions {
        scope,
        work_object: args.work_object.clone(),
        prefer_given: args.prefer_given,
    };
    let strict = scope == Scope::All && !args.prefer_given;
    let mut corrected =
        correct_taking_motions(&mut program, mode, input, (!strict).then_some(&options))?;
    // The corrected bytes move into the output set (only the names are printed later): a
    // copy would hold every file twice.
    let mut set = OutputSet::default();
    for f in &mut corrected.files {
        set.files
            .push((f.file_name.clone(), std::mem::take(&mut f.bytes)));
    }
    set.write_atomically(&args.out)
        .with_context(|| format!("writing the corrected program to {}", args.out.display()))?;
    drop(set);
    let code = if corrected.fully_corrected() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_PARTLY_CORRECTED)
    };
    if args.json {
        outln!("{}", transform_json(&args, &program, &corrected)?)?;
    } else {
        print_transform_summary(&args, &program, &corrected, &c, &frames_used)?;
    }
    Ok(code)
}

/// Refuses a `--frame` or `--tool` value that differs from the program's own declaration of
/// that frame or tool (`--prefer-given` uses the given value instead).
fn check_given(
    program: &Program,
    frames: &HashMap<String, Isometry3<f64>>,
    tool: &ToolArg,
) -> Result<()> {
    let tool = tool.tool()?;
    let mut given: Vec<GivenPose<'_>> = Vec::new();
    let labels: Vec<(String, &Isometry3<f64>)> = frames
        .iter()
        .map(|(name, pose)| (name.clone(), pose))
        .collect();
    let froms: Vec<String> = labels.iter().map(|(n, _)| format!("--frame {n}")).collect();
    for ((name, pose), from) in labels.iter().zip(&froms) {
        given.push(GivenPose {
            name: Some(name),
            pose,
            from,
        });
    }
    if let Some(t) = &tool {
        given.push(GivenPose {
            name: None,
            pose: t,
            from: "--tool",
        });
    }
    check_given_poses(program, &given)
        .map_err(|e| anyhow!("{e} (--prefer-given uses the given value)"))?;
    Ok(())
}

/// The frames the motions use that the program declares, in first-use order: name and
/// declared pose (`base_from_frame`).
fn declared_frames_used(program: &Program) -> Vec<(String, Isometry3<f64>)> {
    program
        .used_frames()
        .into_iter()
        .filter_map(|f| {
            let d = program.frames.get(f.decl?)?;
            Some((f.name.clone(), d.pose))
        })
        .collect()
}

/// The names of the corrected files, as written into `--out`.
fn written_names(corrected: &Corrected) -> Vec<&str> {
    corrected
        .files
        .iter()
        .map(|f| f.file_name.as_str())
        .collect()
}

/// `program transform --json`: the verdicts ([`verdicts_json`]) with the dialect, mode,
/// scope, the count changed, the files written and the notes.
fn transform_json(
    args: &TransformArgs,
    program: &Program,
    corrected: &Corrected,
) -> Result<String> {
    let mut doc = verdicts_json(corrected);
    doc["dialect"] = program.dialect.name().into();
    doc["mode"] = args.mode.as_str().into();
    doc["scope"] = args.scope.as_str().into();
    doc["changed"] = corrected.changed.into();
    doc["written"] = serde_json::json!({
        "dir": args.out.display().to_string(),
        "files": written_names(corrected),
    });
    doc["notes"] = serde_json::to_value(&corrected.notes)?;
    Ok(serde_json::to_string_pretty(&doc)?)
}

/// The terminal summary of `program transform`: what is not corrected first, the files
/// written, the correction `c` (and in frame mode every corrected frame) in the dialect's
/// notation, the notes, and the verdict counts.
fn print_transform_summary(
    args: &TransformArgs,
    program: &Program,
    corrected: &Corrected,
    c: &Isometry3<f64>,
    frames_used: &[(String, Isometry3<f64>)],
) -> Result<()> {
    let summary = verdict_summary(corrected);
    if !corrected.fully_corrected() {
        // The list of what is not corrected comes first.
        out!("{summary}")?;
    }
    outln!(
        "corrected {} ({} mode): {} target(s)/frame(s) changed; written to {}: {}",
        program.dialect,
        args.mode,
        corrected.changed,
        args.out.display(),
        written_names(corrected).join(", ")
    )?;
    let dialect = program.dialect;
    outln!(
        "correction C (real = C * virtual, robot base frame) in {} notation: {}",
        program.dialect,
        dialect.notation(c)
    )?;
    if args.mode == Mode::Frame {
        for (name, pose) in frames_used {
            outln!(
                "corrected frame {} (C * F): {}",
                name,
                dialect.notation(&(c * pose))
            )?;
        }
    }
    for n in &corrected.notes {
        outln!("{}:{}: {}", n.file, n.line, n.message)?;
    }
    if corrected.fully_corrected() {
        out!("{summary}")?;
    }
    Ok(())
}

/// Arguments of `robocal program convert`.
#[derive(Debug, clap::Args)]
struct ConvertArgs {
    #[command(flatten)]
    program: ProgramArg,
    /// Target: csv (a path in the robot base frame, mm and deg, as `check` reads it; joint
    /// targets need --robot), or urscript, krl, rapid, fanuc-ls, inform (a neutral export: motions,
    /// targets in the robot base frame, tool; speeds, zones, I/O and logic are not carried over).
    #[arg(long, value_parser = target_parser(), ignore_case = true)]
    to: ConvertTarget,
    #[command(flatten)]
    robot: ProgramRobot,
    /// Output file, written atomically.
    #[arg(long)]
    out: PathBuf,
}

fn convert(args: ConvertArgs) -> Result<ExitCode> {
    let program = args.program.load()?;
    check_out(
        &args.out,
        robocal_io::OutputKind::File,
        &program_inputs(&program, &args.program, &args.robot, None),
    )?;
    let source = args.program.program.display().to_string();
    let (text, count, notes, what) = if let ConvertTarget::Dialect(target) = args.to {
        let robot = args.robot.robot(&program)?;
        let frames = args.robot.frame_map()?;
        let (motions, notes) = base_path(&program, &frames, robot.as_ref())?;
        let tool = match args.robot.tool.tool()? {
            Some(t) => Some(t),
            None => program_tool(&program)?,
        };
        let e = robocal_programs::export(target, &motions, tool.as_ref(), &source)?;
        (
            e.text,
            motions.len(),
            notes,
            "targets in the robot base frame",
        )
    } else {
        let (motions, notes) = program_base_path(&program, &args.robot)?;
        let text = to_csv(&motions, &source, ARC_STEP_M)?;
        (
            text,
            motions.len(),
            notes,
            "a path CSV in the robot base frame, mm, deg",
        )
    };
    for n in &notes {
        eprintln!("{}:{}: {}", n.file, n.line, n.message);
    }
    eprintln!(
        "not carried over: {}",
        robocal_programs::export::NOT_CARRIED_OVER
    );
    write_file_atomic(&args.out, text.as_bytes())?;
    outln!(
        "exported {count} motions of {source} to {} ({what})",
        args.out.display()
    )?;
    Ok(ExitCode::SUCCESS)
}

/// The program's motions in the robot base frame; joint targets need `--robot`.
pub(crate) fn program_base_path(
    program: &Program,
    robot_arg: &ProgramRobot,
) -> Result<(Vec<PathMotion>, Vec<robocal_programs::Note>)> {
    let robot = robot_arg.robot(program)?;
    if robot.is_none()
        && let Some(line) = has_joint_targets(program)
    {
        bail!(
            "{}:{line}: the program has joint targets; give --robot to compute their poses",
            program.files.first().map_or("", |f| f.name.as_str())
        );
    }
    let frames = robot_arg.frame_map()?;
    Ok(base_path(program, &frames, robot.as_ref())?)
}

/// The rigid transform of a calibration's correction (an affine fit's is refused).
pub(crate) fn rigid_of(
    c: &robocal_registration::AffineTransform<
        robocal_registration::Base,
        robocal_registration::Base,
    >,
) -> Result<Isometry3<f64>> {
    let m = c.to_matrix4();
    let rows: [[f64; 4]; 4] = std::array::from_fn(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)], m[(r, 3)]]);
    rigid_from_rows(&rows).context("the calibration's correction")
}
