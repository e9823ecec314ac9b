//! `robocal calibrate`: the whole pipeline in one command: register the real work object from
//! measured point pairs, compose `real_from_virtual`, move the path onto the real work object,
//! check it, regenerate it, and write the report.

use std::path::{Path as FsPath, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use robocal_kinematics::{JointKind, nalgebra::Point3, pose::LengthUnit, resolve_robot};
use robocal_pathregen::{CellSpec, Path, Waypoint};
use robocal_registration::{
    AffineTransform, Base, FitOptions, Method, Real, Virtual, register, transform_path,
};

use super::check::{CheckOptions, exit_code, read_path, report_of, run_check, write_outputs};

/// Arguments of `robocal calibrate`.
///
/// The path is given in the work-object frame (as written against the CAD model). The cell
/// gives the robot, the tool and `base_from_object` (the virtual work object). The point pairs
/// (`xb,yb,zb,xo,yo,zo`: each point measured with the robot in its base frame, and the same
/// point in work-object coordinates; in the cell's length unit) locate the real work object.
/// The robot then has to follow `base_from_real * P` for every path pose `P`; this is checked
/// and regenerated, and every output is written into --out, all or nothing. Exit code 0 when
/// the calibrated path is feasible, 1 when it is not, 2 on bad input.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Cell file (TOML): robot, tool, base_from_object, optional start_joints and registration.
    #[arg(long)]
    cell: PathBuf,
    /// Point pairs CSV (overrides the cell's registration.pairs).
    #[arg(long)]
    pairs: Option<PathBuf>,
    /// The path in the work-object frame.
    #[arg(long)]
    path: PathBuf,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    check: CheckOptions,
}

/// Measured points in the base frame and the same points in work-object coordinates.
type PointPairs = (Vec<Point3<f64>>, Vec<Point3<f64>>);

/// Reads the point pairs: the named-column file `robocal register` takes
/// (`base_x,base_y,base_z,object_x,object_y,object_z`, unit suffixes allowed), or six columns
/// by position `xb,yb,zb,xo,yo,zo` (optional header), in the cell's length unit.
fn read_pairs(file: &FsPath, unit: LengthUnit) -> Result<PointPairs> {
    let text = std::fs::read_to_string(file)
        .with_context(|| format!("cannot read pairs file {}", file.display()))?;
    let header = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'));
    if header.is_some_and(|h| h.split(',').any(|f| f.trim().starts_with("base_x"))) {
        return super::register::read_pairs(file, unit);
    }
    let to_m = unit.to_si_factor();
    let mut base = Vec::new();
    let mut object = Vec::new();
    let mut seen_row = false;
    for (idx, line) in text.lines().enumerate() {
        let line_no = idx + 1;
        let trimmed = line.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = trimmed.split(',').map(str::trim).collect();
        // Only the first row, and only if it holds no number, is a header: a typo in a data
        // row (`1O,2,3,...`) must be an error, not a silently dropped pair.
        let first_row = !seen_row;
        seen_row = true;
        if first_row && fields.iter().all(|f| f.parse::<f64>().is_err()) {
            continue;
        }
        if fields.len() != 6 {
            bail!(
                "{}:{line_no}: expected 6 fields xb,yb,zb,xo,yo,zo, got {}",
                file.display(),
                fields.len()
            );
        }
        let mut v = [0.0; 6];
        for (col, f) in fields.iter().enumerate() {
            let x: f64 = f.parse().map_err(|_| {
                anyhow::anyhow!(
                    "{}:{line_no}:{}: '{f}' is not a number",
                    file.display(),
                    col + 1
                )
            })?;
            if !x.is_finite() {
                bail!(
                    "{}:{line_no}:{}: not a finite number",
                    file.display(),
                    col + 1
                );
            }
            v[col] = x * to_m;
        }
        base.push(Point3::new(v[0], v[1], v[2]));
        object.push(Point3::new(v[3], v[4], v[5]));
    }
    Ok((base, object))
}

fn matrix_rows(m: &robocal_kinematics::nalgebra::Matrix4<f64>) -> Vec<Vec<f64>> {
    (0..4)
        .map(|r| (0..4).map(|c| m[(r, c)]).collect())
        .collect()
}

/// Runs `robocal calibrate`.
pub fn run(args: Args) -> Result<ExitCode> {
    let cell_text = std::fs::read_to_string(&args.cell)
        .with_context(|| format!("cannot read cell file {}", args.cell.display()))?;
    let cell = CellSpec::parse(&cell_text, &args.cell.display().to_string())?;
    let cell_dir = args.cell.parent().unwrap_or(FsPath::new("."));
    let robot_spec = if cell.robot.ends_with(".toml") || cell.robot.ends_with(".urdf") {
        cell_dir.join(&cell.robot).display().to_string()
    } else {
        cell.robot.clone()
    };
    let robot = resolve_robot(&robot_spec)
        .with_context(|| format!("loading robot '{}'", cell.robot))?
        .with_tool(cell.tool)?;
    let pairs_file = match (&args.pairs, &cell.pairs) {
        (Some(p), _) => p.clone(),
        (None, Some(p)) => cell_dir.join(p),
        (None, None) => bail!("no point pairs: give --pairs or registration.pairs in the cell"),
    };
    let (base_points, object_points) = read_pairs(&pairs_file, cell.length_unit)?;
    let method: Method = cell.registration_method.parse().map_err(|e: String| {
        anyhow::anyhow!("{}: registration.method: {e}", args.cell.display())
    })?;
    let fit = register::<Base, Real>(method, &base_points, &object_points, &FitOptions::default())
        .with_context(|| format!("registering the work object from {}", pairs_file.display()))?;
    let base_from_virtual: AffineTransform<Base, Virtual> =
        AffineTransform::from_matrix4(&cell.base_from_object.to_homogeneous())?;
    let real_from_virtual =
        robocal_registration::real_from_virtual(&fit.transform, &base_from_virtual)?;

    let params = args.check.params()?;
    let units = args.check.units()?;
    let object_path = read_path(&args.path, units)?;
    let poses: Vec<_> = object_path.waypoints.iter().map(|w| w.pose).collect();
    let moved = transform_path(&fit.transform, &poses);
    let base_path = Path::new(
        object_path
            .waypoints
            .iter()
            .zip(&moved.poses)
            .map(|(w, p)| Waypoint {
                pose: *p,
                ..w.clone()
            })
            .collect(),
    );
    let start = match (args.check.start(&robot)?, &cell.start_joints) {
        (Some(q), _) => Some(q),
        (None, Some(q)) => {
            let a = cell.angle_unit.to_si_factor();
            let l = cell.length_unit.to_si_factor();
            if q.len() != robot.n_joints() {
                bail!(
                    "{}: start_joints has {} values, the robot has {} joints",
                    args.cell.display(),
                    q.len(),
                    robot.n_joints()
                );
            }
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
        (None, None) => None,
    };
    eprintln!(
        "registered the real work object ({method}, {} pairs): residual RMS {:.3} mm, max {:.3} mm",
        base_points.len(),
        fit.diagnostics.rms_m * 1e3,
        fit.diagnostics.max_m * 1e3
    );
    let search = run_check(&robot, &base_path, start.as_deref(), &args.check, &params)?;
    let mut report = report_of(&search, &robot);
    // How far the calibration moves each waypoint from where the CAD model put it.
    let corrections: Vec<f64> = object_path
        .waypoints
        .iter()
        .zip(&moved.poses)
        .map(|(w, p)| {
            ((cell.base_from_object * w.pose).translation.vector - p.translation.vector).norm()
        })
        .collect();
    report.extra.insert(
        "calibration".into(),
        serde_json::json!({
            "method": method.name(),
            "pairs": base_points.len(),
            "residual_rms_m": fit.diagnostics.rms_m,
            "residual_max_m": fit.diagnostics.max_m,
            "outliers": fit.diagnostics.outliers,
            "base_from_real": matrix_rows(&fit.transform.to_matrix4()),
            "base_from_virtual": matrix_rows(&base_from_virtual.to_matrix4()),
            "real_from_virtual": matrix_rows(&real_from_virtual.to_matrix4()),
            "orthonormality_error": fit.polar.orthonormality_error,
            "waypoint_correction_m": corrections,
        }),
    );
    write_outputs(&args.out, &search.chosen, &report, &robot, units)?;
    let max_corr = corrections.iter().fold(0.0_f64, |a, b| a.max(*b));
    println!(
        "Calibration moved the program by up to {:.2} mm (real vs CAD work object).",
        max_corr * 1e3
    );
    print!("{}", report.summary());
    println!("  outputs written to {}", args.out.display());
    Ok(exit_code(&report))
}
