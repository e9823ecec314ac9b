//! `robocal ik`: inverse kinematics for one target pose or a CSV file of them.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use robocal_ik::{IkSolution, IkSolver, SolverKind};
use robocal_progress::Progress;
use robocal_report::TerminalProgress;

use robocal_kinematics::{
    JointKind, Robot,
    nalgebra::Isometry3,
    pose::{AngleUnit, LengthUnit, pose_from_xyzrpy},
};

use crate::common::{joints_to_si, parse_list, parse_pose};

/// `--solver`: every [`SolverKind`] with its description in the help, parsed once.
fn solver_parser() -> impl TypedValueParser<Value = SolverKind> {
    PossibleValuesParser::new(
        SolverKind::ALL.map(|kind| PossibleValue::new(kind.name()).help(kind.description())),
    )
    .try_map(|name| name.parse::<SolverKind>())
}

/// Arguments of `robocal ik`.
///
/// Single target: `robocal ik --robot indy7 --target 400,100,600,180,0,90`.
/// Batch: `robocal ik --robot indy7 --targets targets.csv [--seeds seeds.csv] --out results.csv`.
/// The exit code is 1 when a target was not solved within tolerance (a results file is still
/// written completely, with `converged = false` rows holding the best attempt).
#[derive(Debug, clap::Args)]
#[command(mut_arg("robot", |a| a.required(true).help(
    "Robot: built-in name (indy7, ur5e, puma560, panda) or a .toml / .urdf model file"
)))]
pub(crate) struct Args {
    #[command(flatten)]
    robot: crate::common::RobotArg,
    /// Target TCP pose x,y,z,u,v,w (thesis RPY, R = Rz(w) Ry(v) Rx(u)).
    #[arg(
        long,
        allow_hyphen_values = true,
        conflicts_with = "targets",
        required_unless_present = "targets"
    )]
    target: Option<String>,
    /// CSV of target poses x,y,z,u,v,w, one per row (a header row is optional).
    #[arg(long, value_name = "FILE", requires = "out")]
    targets: Option<PathBuf>,
    /// CSV of seeds q1..qn, one per target row (degrees unless --angle-unit rad).
    #[arg(
        long,
        value_name = "FILE",
        requires = "targets",
        conflicts_with_all = ["target", "seed"]
    )]
    seeds: Option<PathBuf>,
    /// Results CSV (batch mode, with --targets): q1..qn in degrees, converged,
    /// position_error_m, rotation_error_rad, iterations, restarts, time_ns.
    #[arg(
        long,
        value_name = "FILE",
        requires = "targets",
        conflicts_with = "target"
    )]
    out: Option<PathBuf>,
    /// Seed joints q1,...,qn for a single target (degrees unless --angle-unit rad).
    #[arg(long, allow_hyphen_values = true, conflicts_with = "targets")]
    seed: Option<String>,
    /// Unit of target positions (and prismatic joints): mm or m.
    #[arg(long, default_value = "mm", value_parser = clap::value_parser!(LengthUnit))]
    length_unit: LengthUnit,
    /// Unit of target angles and seeds: deg or rad.
    #[arg(long, default_value = "deg", value_parser = clap::value_parser!(AngleUnit))]
    angle_unit: AngleUnit,
    /// No progress bar and no summary line (errors still go to stderr).
    #[arg(long, short = 'q')]
    quiet: bool,
    /// Solver.
    #[arg(long, default_value = "global", value_parser = solver_parser())]
    solver: SolverKind,
    /// Position tolerance, mm (default 1e-3 mm = 1e-6 m).
    #[arg(long, default_value_t = 1e-3)]
    position_tolerance_mm: f64,
    /// Rotation tolerance (angle of the residual rotation), degrees (default 1e-6 rad).
    #[arg(long, default_value_t = 1e-6_f64.to_degrees())]
    rotation_tolerance_deg: f64,
    /// Print JSON instead of a table (single target; not with --targets).
    #[arg(long, conflicts_with = "targets")]
    json: bool,
}

/// Joint values for output: degrees for revolute joints, mm for prismatic ones.
fn joints_for_output(robot: &Robot, q: &[f64]) -> Vec<f64> {
    robot
        .joints()
        .iter()
        .zip(q)
        .map(|(j, v)| match j.kind {
            JointKind::Revolute => v.to_degrees(),
            JointKind::Prismatic => v * 1e3,
        })
        .collect()
}

/// Reads a CSV of numbers with `width` columns; an optional first row that is not numeric is a
/// header. Errors name the file, line and column.
/// Each row comes with its 1-based line number.
fn read_numeric_csv(path: &Path, width: usize, what: &str) -> Result<Vec<(u64, Vec<f64>)>> {
    // Bounded in size and checked for UTF-8 (with its line) before the CSV reader sees it.
    let text = robocal_io::read_text(path)?;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut rows = Vec::new();
    for (idx, record) in reader.records().enumerate() {
        let record = record.with_context(|| format!("{}: malformed CSV", path.display()))?;
        let line = record.position().map_or(idx as u64 + 1, |p| p.line());
        if record.iter().all(|f| f.is_empty()) {
            continue;
        }
        // Only a first row without any number is a header: a typo in the first data row
        // (`4O0,0,600,...`) must be an error, not a silently dropped target.
        let header = idx == 0 && record.iter().all(|f| f.parse::<f64>().is_err());
        if header {
            continue;
        }
        if record.len() != width {
            bail!(
                "{}:{line}: expected {width} columns ({what}), got {}",
                path.display(),
                record.len()
            );
        }
        let mut row = Vec::with_capacity(width);
        for (col, field) in record.iter().enumerate() {
            let v: f64 = field.parse().map_err(|_| {
                anyhow::anyhow!(
                    "{}:{line}: column {} ('{field}') is not a number",
                    path.display(),
                    col + 1
                )
            })?;
            if !v.is_finite() {
                bail!(
                    "{}:{line}: column {} is not finite",
                    path.display(),
                    col + 1
                );
            }
            row.push(v);
        }
        rows.push((line, row));
    }
    Ok(rows)
}

/// Runs `robocal ik`.
pub(crate) fn run(args: Args) -> Result<ExitCode> {
    if let Some(out) = &args.out {
        let robot_file = std::path::PathBuf::from(args.robot.spec().unwrap_or_default());
        let inputs = args.targets.iter().chain(&args.seeds).chain([&robot_file]);
        crate::common::check_out(
            out,
            robocal_io::OutputKind::File,
            &inputs.collect::<Vec<_>>(),
        )?;
    }
    let robot = args.robot.require()?;
    let mut solver = build_solver(&args, &robot)?;
    match (&args.target, &args.targets, &args.out) {
        (Some(target), _, _) => run_single(&args, &robot, solver.as_mut(), target),
        (None, Some(targets), Some(out)) => run_batch(&args, &robot, solver.as_mut(), targets, out),
        (None, Some(_), None) => bail!("--targets needs --out"),
        (None, None, _) => bail!("give --target or --targets"),
    }
}

/// The solver `--solver` names, with the tolerances of the flags (set once, in SI).
fn build_solver(args: &Args, robot: &Robot) -> Result<Box<dyn IkSolver + Send>> {
    for (flag, value) in [
        ("--position-tolerance-mm", args.position_tolerance_mm),
        ("--rotation-tolerance-deg", args.rotation_tolerance_deg),
    ] {
        if !(value.is_finite() && value > 0.0) {
            bail!("{flag} must be > 0 (and finite), got {value}");
        }
    }
    let mut config = args.solver.default_config();
    config.local.position_tolerance_m = args.position_tolerance_mm * 1e-3;
    config.local.rotation_tolerance_rad = args.rotation_tolerance_deg.to_radians();
    args.solver
        .build(robot.clone(), &config)
        .with_context(|| format!("solver '{}' for robot '{}'", args.solver, robot.name()))
}

/// Exit code: 0 when every target was solved, 1 otherwise.
fn exit_code(all_solved: bool) -> ExitCode {
    if all_solved {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

/// `--target` (with an optional `--seed`): solves it and prints the result.
fn run_single(
    args: &Args,
    robot: &Robot,
    solver: &mut (dyn IkSolver + Send),
    target: &str,
) -> Result<ExitCode> {
    let (length, angle) = (args.length_unit, args.angle_unit);
    let target = parse_pose("--target", target, length, angle)?;
    let seed = match &args.seed {
        Some(s) => {
            let given = parse_list("--seed", s)?;
            let q = joints_to_si("--seed", robot, &given, angle, length)?;
            if let Some((j, name)) = robot.first_limit_violation(&q) {
                bail!(
                    "--seed: joint {} ({name}) = {} {} is outside {}",
                    j + 1,
                    given[j],
                    unit_of(robot, j, angle, length),
                    limits_for_user(robot, j, angle, length)
                );
            }
            Some(q)
        }
        None => None,
    };
    let t0 = Instant::now();
    let solution = solver
        .attempt(&target, seed.as_deref())
        .context("--target/--seed")?;
    let time_ns = t0.elapsed().as_nanos();
    print_single(robot, &solver.name(), &solution, time_ns, args.json)?;
    Ok(exit_code(solution.converged))
}

/// `--targets` (with optional `--seeds`): solves every row and writes `--out` all or nothing.
fn run_batch(
    args: &Args,
    robot: &Robot,
    solver: &mut (dyn IkSolver + Send),
    targets_path: &Path,
    out: &Path,
) -> Result<ExitCode> {
    let rows = read_numeric_csv(targets_path, 6, "x,y,z,u,v,w")?;
    let (l, a) = (
        args.length_unit.to_si_factor(),
        args.angle_unit.to_si_factor(),
    );
    let targets: Vec<Isometry3<f64>> = rows
        .iter()
        .map(|(_, v)| {
            pose_from_xyzrpy([v[0] * l, v[1] * l, v[2] * l, v[3] * a, v[4] * a, v[5] * a])
        })
        .collect();
    let seeds = match &args.seeds {
        Some(path) => Some(read_seeds(args, robot, path, targets_path, targets.len())?),
        None => None,
    };
    let mut text = results_header(robot.n_joints());
    let mut failures = 0;
    let bars = TerminalProgress::new(args.quiet);
    bars.begin("solving IK", targets.len() as u64);
    for (k, target) in targets.iter().enumerate() {
        let seed = seeds.as_ref().map(|s| s[k].as_slice());
        let t0 = Instant::now();
        let result = solver.attempt(target, seed);
        let time_ns = t0.elapsed().as_nanos();
        let solution =
            result.with_context(|| format!("{}:{}", targets_path.display(), rows[k].0))?;
        if !solution.converged {
            failures += 1;
        }
        push_result_row(&mut text, robot, &solution, time_ns);
        bars.advance(1);
    }
    bars.finish();
    write_atomic(out, &text)?;
    if !args.quiet {
        eprintln!(
            "{} targets, {} solved, {} not solved ({}); results: {}",
            targets.len(),
            targets.len() - failures,
            failures,
            solver.name(),
            out.display()
        );
    }
    Ok(exit_code(failures == 0))
}

/// Reads `--seeds`: one row of joints per target, each within the joint limits.
fn read_seeds(
    args: &Args,
    robot: &Robot,
    path: &Path,
    targets_path: &Path,
    n_targets: usize,
) -> Result<Vec<Vec<f64>>> {
    let n = robot.n_joints();
    let raw = read_numeric_csv(path, n, &format!("q1..q{n}"))?;
    if raw.len() != n_targets {
        bail!(
            "{}: {} seed rows for {} targets in {}",
            path.display(),
            raw.len(),
            n_targets,
            targets_path.display()
        );
    }
    let mut seeds = Vec::with_capacity(raw.len());
    for (line, r) in &raw {
        let q = joints_to_si(
            &path.display().to_string(),
            robot,
            r,
            args.angle_unit,
            args.length_unit,
        )?;
        if let Some((j, name)) = robot.first_limit_violation(&q) {
            bail!(
                "{}:{}: column {} ({name}) = {} {} is outside the joint limits {}",
                path.display(),
                line,
                j + 1,
                r[j],
                unit_of(robot, j, args.angle_unit, args.length_unit),
                limits_for_user(robot, j, args.angle_unit, args.length_unit)
            );
        }
        seeds.push(q);
    }
    Ok(seeds)
}

/// The user's unit of joint `j`: the angle unit for a revolute joint, else the length unit.
fn unit_of(robot: &Robot, j: usize, angle: AngleUnit, length: LengthUnit) -> &'static str {
    match robot.joints()[j].kind {
        JointKind::Revolute => angle.name(),
        JointKind::Prismatic => length.name(),
    }
}

/// Joint `j`'s limits in the user's unit, e.g. `[-175, 175] deg` (rounded to 1e-6).
fn limits_for_user(robot: &Robot, j: usize, angle: AngleUnit, length: LengthUnit) -> String {
    let joint = &robot.joints()[j];
    let factor = match joint.kind {
        JointKind::Revolute => angle.to_si_factor(),
        JointKind::Prismatic => length.to_si_factor(),
    };
    let r = |v: f64| (v / factor * 1e6).round() / 1e6;
    format!(
        "[{}, {}] {}",
        r(joint.limits.lower),
        r(joint.limits.upper),
        unit_of(robot, j, angle, length)
    )
}

/// The results CSV header: q1..qn, then the solve's figures.
fn results_header(n: usize) -> String {
    let mut header: Vec<String> = (1..=n).map(|i| format!("q{i}")).collect();
    header.extend(
        [
            "converged",
            "position_error_m",
            "rotation_error_rad",
            "iterations",
            "restarts",
            "time_ns",
        ]
        .map(String::from),
    );
    let mut text = header.join(",");
    text.push('\n');
    text
}

/// Appends one results row (joints in degrees / mm).
fn push_result_row(text: &mut String, robot: &Robot, solution: &IkSolution, time_ns: u128) {
    let mut fields: Vec<String> = joints_for_output(robot, &solution.q)
        .iter()
        .map(|v| format!("{v:.9}"))
        .collect();
    fields.push(solution.converged.to_string());
    fields.push(format!("{:e}", solution.position_error_m));
    fields.push(format!("{:e}", solution.rotation_error_rad));
    fields.push(solution.iterations.to_string());
    fields.push(solution.restarts.to_string());
    fields.push(time_ns.to_string());
    text.push_str(&fields.join(","));
    text.push('\n');
}

fn print_single(
    robot: &Robot,
    solver: &str,
    s: &IkSolution,
    time_ns: u128,
    json: bool,
) -> Result<()> {
    let q_out = joints_for_output(robot, &s.q);
    if json {
        let doc = serde_json::json!({
            "solver": solver,
            "converged": s.converged,
            "q_deg": q_out,
            "q_rad": s.q,
            "position_error_m": s.position_error_m,
            "rotation_error_rad": s.rotation_error_rad,
            "iterations": s.iterations,
            "restarts": s.restarts,
            "min_manipulability": if s.min_manipulability.is_finite() { Some(s.min_manipulability) } else { None },
            "max_damping": s.max_damping,
            "termination": format!("{:?}", s.termination),
            "time_ns": time_ns as u64,
        });
        outln!("{}", serde_json::to_string_pretty(&doc)?)?;
    } else {
        outln!(
            "{} IK ({solver}): {}",
            robot.name(),
            if s.converged {
                "converged"
            } else {
                "NOT converged (best attempt)"
            }
        )?;
        for (name, v) in robot.joint_names().zip(&q_out) {
            outln!("  {name:<14} {v:>12.6}")?;
        }
        outln!("  position error  {:.3e} m", s.position_error_m)?;
        outln!("  rotation error  {:.3e} rad", s.rotation_error_rad)?;
        outln!(
            "  iterations {}  restarts {}  ({:?})",
            s.iterations,
            s.restarts,
            s.termination
        )?;
        outln!(
            "  min manipulability {:.4e}  max damping {:.4e}",
            s.min_manipulability,
            s.max_damping
        )?;
        outln!("  time {:.1} us", time_ns as f64 / 1e3)?;
    }
    Ok(())
}

/// Writes `contents` to `path` all or nothing (see `robocal_io::write_file_atomic`).
fn write_atomic(path: &Path, contents: &str) -> Result<()> {
    Ok(robocal_io::write_file_atomic(path, contents.as_bytes())?)
}
