//! `cargo xtask ik-report`: the IK performance tables (solve rate, median, p99
//! and mean time per solve for every solver, random and tracking seeds, Indy 7 and Panda).
//!
//! Times are `std::time::Instant` around each solve alone, single-threaded, in whatever
//! profile xtask was built with (the dev profile builds the ik crate at opt-level 2). The tables go to
//! stdout, `target/ik-report/performance.md` and `docs/performance.md`.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use robocal_ik::benchmark::{Problem, SeedCase, Timing, time_solver};
use robocal_ik::{GlobalConfig, IkConfig, SolverKind, StepRuleKind};

/// Arguments of `cargo xtask ik-report`.
#[derive(Debug, clap::Args)]
pub(crate) struct IkReportArgs {
    /// Targets per robot and case.
    #[arg(long, default_value_t = 2000)]
    pub targets: usize,
    /// Robots (comma-separated built-in names).
    #[arg(long, default_value = "indy7,panda")]
    pub robots: String,
    /// Seed of the problem RNG.
    #[arg(long, default_value_t = 20260101)]
    pub rng_seed: u64,
    /// Only these solvers (comma-separated names; default: every rule alone and with restarts).
    #[arg(long)]
    pub solvers: Option<String>,
    /// Do not write docs/performance.md (stdout and target/ik-report only).
    #[arg(long)]
    pub no_docs: bool,
}

/// Every solver name of the report: each rule alone, then each rule with restarts, then the
/// default `global`.
fn solver_names() -> Vec<SolverKind> {
    let mut kinds: Vec<SolverKind> = StepRuleKind::ALL.map(SolverKind::Single).to_vec();
    kinds.extend(
        StepRuleKind::ALL
            .into_iter()
            .filter(|k| *k != StepRuleKind::Transpose)
            .map(SolverKind::Global),
    );
    // The default solver last: restarts around a tuned LM with early abandonment.
    kinds.push(SolverKind::DefaultGlobal);
    kinds
}

fn us(ns: f64) -> String {
    if ns < 10_000.0 {
        format!("{:.2}", ns / 1e3)
    } else {
        format!("{:.1}", ns / 1e3)
    }
}

fn table(rows: &[Timing]) -> String {
    let mut s = String::from(
        "| solver | solved | rate % | median us | p99 us | mean us | mean iterations | mean restarts |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for t in rows {
        let _ = writeln!(
            s,
            "| {} | {}/{} | {:.2} | {} | {} | {} | {:.1} | {:.2} |",
            t.solver,
            t.solved,
            t.total,
            t.solve_rate_percent(),
            us(t.median_ns),
            us(t.p99_ns),
            us(t.mean_ns),
            t.mean_iterations,
            t.mean_restarts
        );
    }
    s
}

/// Runs the report.
pub(crate) fn run(args: IkReportArgs, root: PathBuf) -> Result<ExitCode> {
    let local = IkConfig::default();
    let global = GlobalConfig::default();
    let mut md = header(&args, &local, &global);
    for robot_name in args.robots.split(',').map(str::trim) {
        let robot = robocal_kinematics::builtin(robot_name)
            .with_context(|| format!("robot '{robot_name}'"))?;
        for case in [SeedCase::Random, SeedCase::Tracking { sigma: 0.05 }] {
            let rows = case_rows(&args, &robot, robot_name, case, &local, &global)?;
            let _ = writeln!(
                md,
                "### {robot_name}, {} seeds\n\n{}",
                case.name(),
                table(&rows)
            );
        }
    }
    print!("{md}");
    let out_dir = root.join("target").join("ik-report");
    std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let out = out_dir.join("performance.md");
    robocal_thesis::write_atomic(&out, &md)?;
    println!("written: {}", out.display());
    if !args.no_docs {
        let docs = root.join("docs").join("performance.md");
        let existing = std::fs::read_to_string(&docs).unwrap_or_default();
        robocal_thesis::write_atomic(&docs, &splice_section(&existing, &md))?;
        println!("written: {}", docs.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// The report's heading and the paragraph saying how it was measured.
fn header(args: &IkReportArgs, local: &IkConfig, global: &GlobalConfig) -> String {
    let tolerances = (local.position_tolerance_m, local.rotation_tolerance_rad);
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Inverse kinematics (`cargo xtask ik-report`)\n\n\
         {} targets per robot from joints uniform within the limits (ChaCha8, seed {}); \
         tolerance {:e} m / {:e} rad, re-checked with FK; time per solve with \
         `std::time::Instant`, one thread. Single-attempt solvers: at most {} iterations from \
         the seed. `global-*`: the seed first, then uniform random restarts, at most {} \
         iterations per attempt and {} attempts. `global` (the default solver): the same \
         restarts around LM with `lambda = 0.1`, attempts abandoned when their error score \
         does not halve within 5 iterations. `random`: seeds uniform within the limits; \
         `tracking`: target joints plus N(0, 0.05 rad) noise.\n",
        args.targets,
        args.rng_seed,
        tolerances.0,
        tolerances.1,
        local.max_iterations,
        global.local.max_iterations,
        global.max_attempts
    );
    md
}

/// Times every solver of `--solvers` (default: [`solver_names`]) on one robot and seed case,
/// one row each; a solver that cannot be built for the robot is skipped with a note on
/// stderr.
fn case_rows(
    args: &IkReportArgs,
    robot: &robocal_kinematics::Robot,
    robot_name: &str,
    case: SeedCase,
    local: &IkConfig,
    global: &GlobalConfig,
) -> Result<Vec<Timing>> {
    let tolerances = (local.position_tolerance_m, local.rotation_tolerance_rad);
    let problem = Problem::new(robot, case, args.targets, args.rng_seed);
    let mut rows = Vec::new();
    let kinds = match &args.solvers {
        Some(list) => list
            .split(',')
            .map(|s| s.trim().parse::<SolverKind>())
            .collect::<Result<Vec<_>, _>>()
            .context("--solvers")?,
        None => solver_names(),
    };
    for kind in kinds {
        let name = kind.name();
        let config = if kind.restarts() {
            *global
        } else {
            GlobalConfig {
                local: *local,
                ..*global
            }
        };
        let mut solver = match kind.build(robot.clone(), &config) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("{robot_name} {name}: skipped ({e})");
                continue;
            }
        };
        let t = time_solver(&mut *solver, &problem, tolerances);
        eprintln!(
            "{robot_name} {} {name}: {:.2} % median {} us mean {} us",
            case.name(),
            t.solve_rate_percent(),
            us(t.median_ns),
            us(t.mean_ns)
        );
        rows.push(t);
    }
    Ok(rows)
}

const BEGIN: &str = "<!-- ik-report:begin (generated by `cargo xtask ik-report`) -->";
const END: &str = "<!-- ik-report:end -->";

/// Replaces the generated section of `docs/performance.md`, keeping everything else.
fn splice_section(existing: &str, section: &str) -> String {
    let block = format!("{BEGIN}\n{section}{END}\n");
    match (existing.find(BEGIN), existing.find(END)) {
        (Some(b), Some(e)) if e > b => {
            format!(
                "{}{}{}",
                &existing[..b],
                block,
                &existing[e + END.len()..].trim_start_matches('\n')
            )
        }
        _ if existing.trim().is_empty() => format!("# Performance\n\n{block}"),
        _ => format!("{}\n{block}", existing.trim_end()),
    }
}
