//! `robocal transform`: applies `real_from_virtual` to every pose of a path (thesis eq 3.8).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use robocal_kinematics::pose::{AngleUnit, LengthUnit, pose_from_xyzrpy, xyzrpy_from_pose};
use robocal_registration::{AffineTransform, Real, Virtual, transform_path};

use super::register::{read_numeric_csv, read_transform_json, write_atomic};
use crate::common::{angle_unit, length_unit};

/// Arguments of `robocal transform`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Path CSV with columns x,y,z,u,v,w (RPY, R = Rz(w) Ry(v) Rx(u)) in the virtual work
    /// object frame; an optional `row` column is carried over.
    #[arg(long)]
    path: PathBuf,
    /// Transform JSON `{"matrix": [[4x4]]}` (translation in metres), as printed by
    /// `register --json` or `compose`.
    #[arg(long)]
    transform: PathBuf,
    /// Output CSV (same columns and units as the input), written atomically.
    #[arg(long)]
    out: PathBuf,
    /// Unit of x, y, z: mm or m.
    #[arg(long, default_value = "mm")]
    length_unit: String,
    /// Unit of u, v, w: deg or rad.
    #[arg(long, default_value = "deg")]
    angle_unit: String,
}

/// Runs `robocal transform`.
pub fn run(args: Args) -> Result<ExitCode> {
    let length = length_unit(&args.length_unit)?;
    let angle = angle_unit(&args.angle_unit)?;
    let real_from_virtual: AffineTransform<Real, Virtual> = read_transform_json(&args.transform)?;
    let (l, a) = (length.to_si_factor(), angle.to_si_factor());
    let rows = read_numeric_csv(
        &args.path,
        &["x", "y", "z", "u", "v", "w"],
        l,
        &[(3, a), (4, a), (5, a)],
    )?;
    if rows.is_empty() {
        bail!("{}: the path has no poses", args.path.display());
    }
    // The optional `row` labels, read separately so that they are carried over verbatim.
    let labels = read_labels(&args.path)?;
    let poses: Vec<_> = rows
        .iter()
        .map(|(_, v)| pose_from_xyzrpy([v[0], v[1], v[2], v[3], v[4], v[5]]))
        .collect();
    let out = transform_path(&real_from_virtual, &poses);
    let (ln, an) = (
        if length == LengthUnit::Mm { "mm" } else { "m" },
        if angle == AngleUnit::Deg {
            "deg"
        } else {
            "rad"
        },
    );
    let mut csv = String::new();
    if labels.is_some() {
        csv.push_str("row,");
    }
    let _ = writeln!(csv, "x_{ln},y_{ln},z_{ln},u_{an},v_{an},w_{an}");
    for (i, pose) in out.poses.iter().enumerate() {
        let p = xyzrpy_from_pose(pose);
        if let Some(labels) = &labels {
            let _ = write!(csv, "{},", labels[i]);
        }
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{}",
            p[0] / l,
            p[1] / l,
            p[2] / l,
            p[3] / a,
            p[4] / a,
            p[5] / a
        );
    }
    write_atomic(&args.out, &csv)?;
    let worst = out.axis_deviation_rad.iter().copied().fold(0.0, f64::max);
    eprintln!(
        "transformed {} poses into {}; transform orthonormality error {:.3e}; \
         re-orthonormalisation changed each rotation by {:.3e} (Frobenius), axes by up to {:.4} deg",
        out.poses.len(),
        args.out.display(),
        out.polar.orthonormality_error,
        out.polar.distance_to_rotation,
        worst.to_degrees()
    );
    Ok(ExitCode::SUCCESS)
}

fn read_labels(path: &std::path::Path) -> Result<Option<Vec<String>>> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_path(path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let Some(col) = reader
        .headers()
        .with_context(|| format!("{}: line 1: bad header", path.display()))?
        .iter()
        .position(|h| h == "row")
    else {
        return Ok(None);
    };
    let mut labels = Vec::new();
    for record in reader.records() {
        let record = record.with_context(|| format!("reading {}", path.display()))?;
        labels.push(record.get(col).unwrap_or("").to_string());
    }
    Ok(Some(labels))
}
