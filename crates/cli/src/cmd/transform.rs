//! `robocal transform`: moves every pose of a path with a transform file whose frames fit
//! the path's frame: a base-frame path takes the base-frame correction of `robocal compose`
//! (or an undeclared `{"matrix": ...}`), a work-object path (`--path-frame object`) takes
//! `base_from_object` (`robocal register`). The result is in the robot base frame.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Result, bail};
use robocal_io::{
    FrameName, PathFrame, Quantity, ResolvedColumn, TextTable, TransformFile, TransformFrames,
    format_number, read_text, write_file_atomic,
};
use robocal_kinematics::nalgebra::Isometry3;
use robocal_kinematics::pose::{Units, pose_from_xyzrpy, xyzrpy_from_pose};
use robocal_registration::{AffineTransform, Base, transform_path};

use super::register::read_transform;
use crate::common::{PathFrameArg, angle_unit, length_unit};

/// Arguments of `robocal transform`.
#[derive(Debug, clap::Args)]
#[command(mut_arg("path_frame", |a| a.default_value("base").help(
    "Frame of the path: base (the robot base frame, the default) or object (the work object's frame)"
)))]
pub(crate) struct Args {
    /// Path CSV with columns x,y,z,u,v,w (RPY, R = Rz(w) Ry(v) Rx(u)) in --path-frame;
    /// every other column (move, tag, speed, row, ...) is carried over unchanged.
    #[arg(long)]
    path: PathBuf,
    /// Transform JSON (translation in metres) whose frames fit the path: the base-frame
    /// correction of `compose` (or an undeclared `{"matrix": [[4x4]]}`) for a base-frame path,
    /// `base_from_object` of `register --json` for a work-object path.
    #[arg(long)]
    transform: PathBuf,
    #[command(flatten)]
    path_frame: PathFrameArg,
    /// Output CSV (same columns and units as the input, robot base frame, a `# frame: base`
    /// comment line first), written atomically.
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
pub(crate) fn run(args: Args) -> Result<ExitCode> {
    let length = length_unit(&args.length_unit)?;
    let angle = angle_unit(&args.angle_unit)?;
    crate::common::check_out(
        &args.out,
        robocal_io::OutputKind::File,
        &[&args.path, &args.transform],
    )?;
    let file = read_transform(&args.transform)?;
    require_fitting_frames(&file, args.path_frame.path_frame.unwrap_or_default())?;
    let transform: AffineTransform<Base, Base> = file.affine()?;
    let source = args.path.display().to_string();
    let table = TextTable::parse(&read_text(&args.path)?, &source)?;
    let wanted = [
        ("x", Quantity::Length),
        ("y", Quantity::Length),
        ("z", Quantity::Length),
        ("u", Quantity::Angle),
        ("v", Quantity::Angle),
        ("w", Quantity::Angle),
    ];
    let units = Units { length, angle };
    let columns = table.resolve(&wanted, units)?;
    let rows = table.numeric_rows(&wanted, units)?;
    if rows.is_empty() {
        bail!("{}: the path has no poses", args.path.display());
    }
    let poses: Vec<_> = rows
        .iter()
        .map(|(_, v)| pose_from_xyzrpy([v[0], v[1], v[2], v[3], v[4], v[5]]))
        .collect();
    let out = transform_path(&transform, &poses);
    let csv = moved_csv(&table, &columns, &out.poses, &source)?;
    write_file_atomic(&args.out, csv.as_bytes())?;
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

/// Checks that the transform file's frames fit a path in `frame`: `base_from_object` (or
/// `base_from_real`) for a work-object path, the base-frame correction for a base-frame path.
fn require_fitting_frames(file: &TransformFile, frame: PathFrame) -> Result<()> {
    if frame == PathFrame::Object {
        file.require(
            &[
                TransformFrames::BASE_FROM_OBJECT,
                TransformFrames {
                    to: FrameName::Base,
                    from: FrameName::Real,
                },
            ],
            "a path in the work-object frame (--path-frame object)",
            false,
        )?;
    } else {
        file.require(
            &[TransformFrames::BASE_CORRECTION],
            "a path in the robot base frame (use --path-frame object for a work-object path)",
            false,
        )?;
    }
    Ok(())
}

/// The output CSV: a `# frame: base` line, then the input `table` with the six pose cells
/// (`columns`) of every row rewritten from the moved `poses`, in the column's own unit, and
/// every other cell carried through.
///
/// # Errors
/// A moved value that is not finite in its column's unit (named by `source` and line).
fn moved_csv(
    table: &TextTable,
    columns: &[ResolvedColumn],
    poses: &[Isometry3<f64>],
    source: &str,
) -> Result<String> {
    // Every column is carried through; the six pose cells are rewritten in their own units.
    let mut csv = String::from(
        "# frame: base (robot base frame): moved by robocal transform; R = Rz(w) Ry(v) Rx(u)\n",
    );
    let _ = writeln!(csv, "{}", table.headers.join(","));
    for ((line, cells), pose) in table.rows.iter().zip(poses) {
        let p = xyzrpy_from_pose(pose);
        let mut cells = cells.clone();
        cells.resize(table.headers.len().max(cells.len()), String::new());
        for (k, c) in columns.iter().enumerate() {
            // Checked in the output's unit: a finite value in metres may overflow in mm.
            let value = p[k] / c.factor;
            if !value.is_finite() {
                bail!(
                    "{source}:{line}: the moved {} is not a finite number in the column's unit ({}); the transform moves the path out of range; nothing written",
                    c.header,
                    p[k]
                );
            }
            cells[c.index] = format_number(value);
        }
        let _ = writeln!(csv, "{}", cells.join(","));
    }
    Ok(csv)
}
