//! `robocal register`: the work-object frame from measured point pairs; plus the readers
//! that `transform`, `compose` and `calibrate` share (pairs, transform JSON).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow};
use robocal_io::{
    PointPairs, TransformFile, TransformFrames, parse_pairs_csv, parse_transform_json, read_text,
    transform_json, write_file_atomic,
};
use robocal_kinematics::pose::LengthUnit;
use robocal_registration::{
    Base, FitOptions, FrameUncertainty, Method, Object, Registration, UncertaintyOptions, register,
};

use crate::common::length_unit;

/// Arguments of `robocal register`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {
    /// CSV of point pairs with columns base_x,base_y,base_z,object_x,object_y,object_z
    /// (a `_mm` or `_m` suffix on a column name overrides --length-unit for that column).
    #[arg(long)]
    pairs: PathBuf,
    /// rigid (least squares, the normal choice), similarity (rigid + scale), affine (the
    /// thesis's 12-parameter regression) or three-point (exactly three pairs: origin, +X, XY).
    #[arg(long, default_value = "rigid")]
    method: String,
    /// Unit of the coordinates in the CSV: mm or m.
    #[arg(long, default_value = "mm")]
    length_unit: String,
    /// Print JSON (SI: matrix translation and residuals in metres) instead of a table.
    #[arg(long)]
    json: bool,
    /// Also write the transform JSON (`base_from_object`, frames declared) to this file,
    /// atomically.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also print base_from_object in a controller's notation, ready to type on the pendant:
    /// abb `[[x,y,z],[q1,q2,q3,q4]]`, kuka `{X,Y,Z,A,B,C}`, ur `p[x,y,z,rx,ry,rz]`, fanuc
    /// X,Y,Z,W,P,R (a `notation` key with --json). Needs a rigid fit.
    #[arg(long)]
    notation: Option<String>,
    /// The noise of each measured coordinate, mm (standard deviation): the sigma of the
    /// covariance. Default: estimated from the residuals, RSS / (3n - k).
    #[arg(long = "sigma-mm", visible_alias = "sigma")]
    sigma_mm: Option<f64>,
}

/// A fit with what is derived from it: its uncertainty (or why there is none) and every
/// warning of the fit and of the uncertainty, in that order.
struct Registered {
    method: Method,
    fit: Registration<Base, Object>,
    uncertainty: robocal_registration::Result<FrameUncertainty>,
    warnings: Vec<String>,
}

/// Runs `robocal register`.
pub(crate) fn run(args: Args) -> Result<ExitCode> {
    let method: Method = args
        .method
        .parse()
        .map_err(|e: String| anyhow!("--method: {e}"))?;
    let unit = length_unit(&args.length_unit)?;
    if let Some(out) = &args.out {
        crate::common::check_out(out, robocal_io::OutputKind::File, &[&args.pairs])?;
    }
    let pairs = read_pairs(&args.pairs, unit)?;
    let registered = fit_pairs(&args, method, &pairs)?;
    let serde_json::Value::Object(mut extra) = diagnostics_json(&registered) else {
        return Err(anyhow!("internal: the diagnostics are not a JSON object"));
    };
    let pendant = match &args.notation {
        Some(n) => {
            let text = pendant_notation(n, &registered)?;
            extra.insert("notation".into(), serde_json::Value::String(text.clone()));
            Some((n.clone(), text))
        }
        None => None,
    };
    let fit = &registered.fit;
    let text = transform_json(
        TransformFrames::BASE_FROM_OBJECT,
        &fit.transform.to_matrix4(),
        extra,
    );
    if let Some(out) = &args.out {
        write_file_atomic(out, text.as_bytes())?;
    }
    if args.json {
        out!("{text}")?;
        return Ok(ExitCode::SUCCESS);
    }
    let (scale, name) = match unit {
        LengthUnit::Mm => (1e3, "mm"),
        _ => (1.0, "m"),
    };
    print_matrix(&registered, pairs.base.len(), scale, name)?;
    if let Some((n, p)) = &pendant {
        outln!("base_from_object in {n} notation: {p}")?;
    }
    print_fit_quality(fit, scale, name)?;
    print_uncertainty(&registered.uncertainty)?;
    for w in &registered.warnings {
        outln!("warning: {w}")?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Fits `pairs` with `method` and estimates the frame's uncertainty (with `--sigma-mm`
/// when given, which must be a positive number).
fn fit_pairs(args: &Args, method: Method, pairs: &PointPairs) -> Result<Registered> {
    let fit = register::<Base, Object>(method, &pairs.base, &pairs.object, &FitOptions::default())
        .with_context(|| format!("registering the pairs of {}", args.pairs.display()))?;
    let uncertainty_options = UncertaintyOptions {
        measurement_sigma_m: args.sigma_mm.map(|s| s * 1e-3),
        ..UncertaintyOptions::default()
    };
    if let Some(s) = args.sigma_mm
        && !(s.is_finite() && s > 0.0)
    {
        return Err(anyhow!(
            "--sigma-mm: must be a positive number of millimetres, got {s}"
        ));
    }
    let uncertainty = FrameUncertainty::new(&fit, &pairs.base, &pairs.object, &uncertainty_options);
    let mut warnings: Vec<String> = fit
        .diagnostics
        .warnings
        .iter()
        .map(ToString::to_string)
        .collect();
    if let Ok(u) = &uncertainty {
        warnings.extend(u.warnings.iter().map(ToString::to_string));
    }
    Ok(Registered {
        method,
        fit,
        uncertainty,
        warnings,
    })
}

/// The fit's diagnostics, warnings, covariance and uncertainty as the extra keys of the
/// transform JSON (SI: metres, radians; the covariance in the base frame).
fn diagnostics_json(registered: &Registered) -> serde_json::Value {
    let Registered {
        method,
        fit,
        uncertainty,
        warnings,
    } = registered;
    let d = &fit.diagnostics;
    let covariance = uncertainty.as_ref().ok().map(|u| {
        let c = u.covariance();
        (0..6)
            .map(|i| (0..6).map(|j| c[(i, j)]).collect::<Vec<f64>>())
            .collect::<Vec<_>>()
    });
    serde_json::json!({
        "method": method.name(),
        "rms_residual_m": d.rms_m,
        "max_residual_m": d.max_m,
        "residuals_m": d.residual_norms,
        "residual_vectors_m": d.residuals.iter().map(|r| [r.x, r.y, r.z]).collect::<Vec<_>>(),
        "leave_one_out_m": d.leave_one_out_m,
        "outliers": d.outliers.iter().map(|i| i + 1).collect::<Vec<_>>(),
        "orthonormality_error": fit.polar.orthonormality_error,
        "singular_values": [fit.polar.singular_values.x, fit.polar.singular_values.y, fit.polar.singular_values.z],
        "conditioning": {
            "source_spread_m": d.conditioning.source_spread_m,
            "target_spread_m": d.conditioning.target_spread_m,
            "ratio": d.conditioning.ratio,
            "condition_number": d.conditioning.condition_number,
        },
        "warnings": warnings,
        "covariance": covariance,
        "covariance_frame": "base",
        "covariance_order": ["x", "y", "z", "rx", "ry", "rz"],
        "uncertainty": match uncertainty {
            Ok(u) => serde_json::json!({
                "sigma_m": u.sigma_m(),
                "sigma_source": u.sigma_source().as_str(),
                "residual_dof": u.residual_dof(),
                "rotation_95_rad": u.target(&Default::default()).rotation_95_rad,
                "lever_arms_m": u.lever_arms_m(),
            }),
            Err(e) => serde_json::json!({"unavailable": e.to_string()}),
        },
    })
}

/// `base_from_object` in the controller notation `notation` (`--notation`); the fit must be
/// rigid.
fn pendant_notation(notation: &str, registered: &Registered) -> Result<String> {
    let m = registered.fit.transform.to_matrix4();
    let rows: [[f64; 4]; 4] = std::array::from_fn(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)], m[(r, 3)]]);
    let pose = super::program::rigid_from_rows(&rows)
        .with_context(|| format!("--notation: the {} fit", registered.method))?;
    super::program::notation(notation, &pose)
}

/// The table's heading and the 4x4 matrix `base_from_object`, its translation in `name`
/// (`scale` from metres).
fn print_matrix(registered: &Registered, n_pairs: usize, scale: f64, name: &str) -> Result<()> {
    let m = registered.fit.transform.to_matrix4();
    outln!(
        "base_from_object ({} fit of {} pairs, translation in {name})",
        registered.method,
        n_pairs
    )?;
    for r in 0..4 {
        let t = if r < 3 { m[(r, 3)] * scale } else { 1.0 };
        outln!(
            "  [{:>10.6} {:>10.6} {:>10.6} {:>12.4}]",
            m[(r, 0)],
            m[(r, 1)],
            m[(r, 2)],
            t
        )?;
    }
    Ok(())
}

/// Orthonormality, residuals per pair (with leave-one-out and outlier flags) and
/// conditioning, lengths in `name` (`scale` from metres).
fn print_fit_quality(fit: &Registration<Base, Object>, scale: f64, name: &str) -> Result<()> {
    let d = &fit.diagnostics;
    outln!(
        "orthonormality error |L^T L - I|_F = {:.3e}, singular values {:.6} {:.6} {:.6}",
        fit.polar.orthonormality_error,
        fit.polar.singular_values.x,
        fit.polar.singular_values.y,
        fit.polar.singular_values.z
    )?;
    outln!(
        "residuals: RMS {:.4} {name}, max {:.4} {name}",
        d.rms_m * scale,
        d.max_m * scale
    )?;
    outln!("  pair   residual   leave-one-out ({name})")?;
    for (i, r) in d.residual_norms.iter().enumerate() {
        let loo = d.leave_one_out_m[i].map_or("-".to_string(), |l| format!("{:.4}", l * scale));
        let flag = if d.outliers.contains(&i) {
            "  <- likely outlier"
        } else {
            ""
        };
        outln!("  {:>4} {:>10.4} {:>15}{flag}", i + 1, r * scale, loo)?;
    }
    outln!(
        "conditioning: spreads {:.4} {:.4} {:.4} {name}, ratio {:.3e}, condition number {:.3e}",
        d.conditioning.source_spread_m[0] * scale,
        d.conditioning.source_spread_m[1] * scale,
        d.conditioning.source_spread_m[2] * scale,
        d.conditioning.ratio,
        d.conditioning.condition_number
    )?;
    Ok(())
}

/// The frame's 1-sigma uncertainty at the base origin (mm, deg) and its 95 % rotation bound,
/// or why there is none.
fn print_uncertainty(uncertainty: &robocal_registration::Result<FrameUncertainty>) -> Result<()> {
    match uncertainty {
        Ok(u) => {
            let c = u.covariance();
            outln!(
                "uncertainty (sigma {:.4} mm per coordinate, {}; 1-sigma at the base origin): x {:.4} y {:.4} z {:.4} mm, rx {:.5} ry {:.5} rz {:.5} deg; rotation bound (95 %) {:.4} deg",
                u.sigma_m() * 1e3,
                match u.sigma_source() {
                    robocal_registration::SigmaSource::Stated => "stated".to_string(),
                    _ => format!(
                        "from the residuals, {} degrees of freedom",
                        u.residual_dof()
                    ),
                },
                c[(0, 0)].sqrt() * 1e3,
                c[(1, 1)].sqrt() * 1e3,
                c[(2, 2)].sqrt() * 1e3,
                c[(3, 3)].sqrt().to_degrees(),
                c[(4, 4)].sqrt().to_degrees(),
                c[(5, 5)].sqrt().to_degrees(),
                u.target(&Default::default()).rotation_95_rad.to_degrees()
            )?;
        }
        Err(e) => outln!("uncertainty: {e}")?,
    }
    Ok(())
}

/// Reads a pairs CSV (named columns or six by position) in `unit`, metres inside.
pub(crate) fn read_pairs(path: &Path, unit: LengthUnit) -> Result<PointPairs> {
    let text = read_text(path)?;
    Ok(parse_pairs_csv(&text, unit, &path.display().to_string())?)
}

/// Reads a transform JSON file.
pub(crate) fn read_transform(path: &Path) -> Result<TransformFile> {
    let text = read_text(path)?;
    Ok(parse_transform_json(&text, &path.display().to_string())?)
}
