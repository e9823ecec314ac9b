//! `robocal compose`: the base-frame correction `C = base_from_real * inverse(base_from_virtual)`
//! from two transform JSON files.
//!
//! A pose `V` of the CAD program in the robot base frame becomes `C * V`, the same pose on the
//! real work object, also in the base frame: the transform `robocal transform` applies to a
//! base-frame path. The thesis's compound transform `inverse(base_from_real) *
//! base_from_virtual` (its Fig 3.2) maps virtual-object coordinates to real-object
//! coordinates instead; it is printed for comparison as `real_from_virtual`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use robocal_io::{FrameName, TransformFrames, matrix_rows, transform_json, write_file_atomic};
use robocal_registration::{AffineTransform, Base, Real, Virtual, real_from_virtual};

use super::register::read_transform;

/// Arguments of `robocal compose`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// `base_from_real` (the measured work object, e.g. from `register --json`: frames
    /// object -> base).
    #[arg(long)]
    base_from_real: PathBuf,
    /// `base_from_virtual` (the work object of the CAD cell: frames object -> base, or an
    /// undeclared `{"matrix": ...}`).
    #[arg(long)]
    base_from_virtual: PathBuf,
    /// Write the JSON here (atomically) instead of printing it.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also print the correction C in a controller's notation, ready to type on the pendant:
    /// abb `[[x,y,z],[q1,q2,q3,q4]]`, kuka `{X,Y,Z,A,B,C}`, ur `p[x,y,z,rx,ry,rz]`, fanuc
    /// X,Y,Z,W,P,R (on stderr when the JSON goes to stdout).
    #[arg(long)]
    notation: Option<String>,
}

/// What fits `--base-from-real` / `--base-from-virtual`: a work object in the base frame.
fn object_in_base(object: FrameName) -> [TransformFrames; 2] {
    [
        TransformFrames::BASE_FROM_OBJECT,
        TransformFrames {
            to: FrameName::Base,
            from: object,
        },
    ]
}

/// Runs `robocal compose`.
pub(crate) fn run(args: Args) -> Result<ExitCode> {
    if let Some(out) = &args.out {
        crate::common::check_out(
            out,
            robocal_io::OutputKind::File,
            &[&args.base_from_real, &args.base_from_virtual],
        )?;
    }
    let real_file = read_transform(&args.base_from_real)?;
    real_file.require(&object_in_base(FrameName::Real), "--base-from-real", true)?;
    let virtual_file = read_transform(&args.base_from_virtual)?;
    virtual_file.require(
        &object_in_base(FrameName::Virtual),
        "--base-from-virtual",
        true,
    )?;
    let base_from_real: AffineTransform<Base, Real> = real_file.affine()?;
    let base_from_virtual: AffineTransform<Base, Virtual> = virtual_file.affine()?;
    let thesis = real_from_virtual(&base_from_real, &base_from_virtual)
        .with_context(|| format!("inverting {}", args.base_from_real.display()))?;
    let virtual_from_base = base_from_virtual
        .try_inverse()
        .with_context(|| format!("inverting {}", args.base_from_virtual.display()))?;
    let c = base_from_real.to_matrix4() * virtual_from_base.to_matrix4();
    let correction: AffineTransform<Base, Base> =
        AffineTransform::from_matrix4(&c).context("the composed correction")?;
    let polar = correction.polar();
    let mut extra = serde_json::Map::new();
    extra.insert(
        "orthonormality_error".into(),
        polar.orthonormality_error.into(),
    );
    extra.insert(
        "singular_values".into(),
        serde_json::json!([
            polar.singular_values.x,
            polar.singular_values.y,
            polar.singular_values.z
        ]),
    );
    extra.insert(
        "real_from_virtual".into(),
        serde_json::json!(matrix_rows(&thesis.to_matrix4())),
    );
    let text = transform_json(
        TransformFrames::BASE_CORRECTION,
        &correction.to_matrix4(),
        extra,
    );
    let pendant = match &args.notation {
        Some(n) => {
            let rows: [[f64; 4]; 4] =
                std::array::from_fn(|r| [c[(r, 0)], c[(r, 1)], c[(r, 2)], c[(r, 3)]]);
            let pose = super::program::rigid_from_rows(&rows).context("--notation")?;
            Some(format!("{n}: {}", super::program::notation(n, &pose)?))
        }
        None => None,
    };
    match &args.out {
        Some(path) => {
            write_file_atomic(path, text.as_bytes())?;
            if let Some(p) = &pendant {
                outln!("{p}")?;
            }
        }
        None => {
            out!("{text}")?;
            if let Some(p) = &pendant {
                eprintln!("{p}");
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
