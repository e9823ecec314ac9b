//! `cargo xtask`: project chores. `cargo xtask bench [--bench NAME] [-- ARGS]` runs the
//! criterion benchmarks. `cargo xtask reproduce-thesis [--bless] [--out DIR]` runs the
//! thesis validation suite (`robocal-thesis`) and
//! recomputes the thesis's tables, writes `report.json` and `report.md`, prints one line per
//! scenario and exits non-zero only when the result differs from the golden baseline.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use robocal_thesis::golden::{self, Golden};

mod ik_report;

#[derive(Parser)]
#[command(name = "cargo xtask", about = "robocal project chores")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Recompute every thesis table and compare with the printed values and the golden baseline.
    ReproduceThesis(ReproduceArgs),
    /// IK performance tables (solve rate, median/p99/mean time per solve) for docs/performance.md.
    IkReport(ik_report::IkReportArgs),
    /// Run the criterion benchmarks (package `crates/bench`, a workspace of its own).
    Bench(BenchArgs),
}

#[derive(clap::Args)]
struct BenchArgs {
    /// One benchmark: kinematics, ik, registration, uncertainty, pathregen, io, programs or
    /// rapid_fanuc (default: all of them).
    #[arg(long, value_name = "NAME")]
    bench: Option<String>,
    /// Arguments for criterion, after `--` (e.g. `-- --measurement-time 3 tracking`).
    #[arg(last = true)]
    criterion: Vec<String>,
}

/// `cargo bench` on the benchmark package. The benchmarks live in their own workspace so that
/// criterion is never built by `cargo test`; this runs them from any directory of the checkout.
fn bench(args: BenchArgs, root: &std::path::Path) -> anyhow::Result<ExitCode> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = std::process::Command::new(cargo);
    cmd.arg("bench")
        .arg("--manifest-path")
        .arg(root.join("crates").join("bench").join("Cargo.toml"))
        // Under the main target directory (ignored by git), apart from the main workspace's
        // builds: the feature sets differ, so sharing would only rebuild back and forth.
        .arg("--target-dir")
        .arg(root.join("target").join("bench"))
        // Criterion's reports beside the build, not in crates/bench/target.
        .env(
            "CRITERION_HOME",
            root.join("target").join("bench").join("criterion"),
        );
    if let Some(name) = &args.bench {
        cmd.arg("--bench").arg(name);
    }
    if !args.criterion.is_empty() {
        cmd.arg("--").args(&args.criterion);
    }
    let status = cmd
        .status()
        .map_err(|e| anyhow::anyhow!("could not start cargo bench: {e}"))?;
    Ok(if status.success() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

#[derive(clap::Args)]
struct ReproduceArgs {
    /// Rewrite the golden baseline fixtures/golden/reproduce-thesis.json from this run.
    #[arg(long)]
    bless: bool,
    /// Output directory (default: the workspace's target/reproduce-thesis).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

fn reproduce_thesis(args: ReproduceArgs) -> anyhow::Result<ExitCode> {
    let ctx = robocal_thesis::Context::for_workspace();
    let report = robocal_thesis::run_all(&ctx)?;
    let out_dir = args
        .out
        .unwrap_or_else(|| ctx.root().join("target").join("reproduce-thesis"));
    robocal_thesis::write_report(&report, &out_dir)?;
    for scenario in &report.scenarios {
        println!("{}", scenario.summary_line());
    }
    println!("report: {}", out_dir.join("report.md").display());
    let golden_path = golden::golden_path(ctx.root());
    if args.bless {
        robocal_thesis::write_atomic(&golden_path, &Golden::from_report(&report).to_json()?)?;
        println!("blessed: {}", golden_path.display());
        return Ok(ExitCode::SUCCESS);
    }
    let baseline = Golden::read(&golden_path)?;
    let differences = golden::compare(&report, &baseline);
    if differences.is_empty() {
        println!("golden: matches {}", golden_path.display());
        Ok(ExitCode::SUCCESS)
    } else {
        println!(
            "golden: {} difference(s) from {}:",
            differences.len(),
            golden_path.display()
        );
        for d in &differences {
            println!("  {d}");
        }
        println!("run `cargo xtask reproduce-thesis --bless` if the change is intended");
        Ok(ExitCode::FAILURE)
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::ReproduceThesis(args) => reproduce_thesis(args),
        Command::Bench(args) => bench(args, robocal_thesis::Context::for_workspace().root()),
        Command::IkReport(args) => ik_report::run(
            args,
            robocal_thesis::Context::for_workspace()
                .root()
                .to_path_buf(),
        ),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(2)
        }
    }
}
