//! `robocal.register`: the transform between two frames from points seen in both.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use robocal_registration::{
    Base, Conditioning, FitOptions, FrameUncertainty, Method, Object, Polar, UncertaintyOptions,
    register as rs_register,
};

use crate::convert::{self, ArrayIn};
use crate::error;

/// A fitted transform and its diagnostics (all lengths in metres).
#[pyclass(module = "robocal", name = "Registration", frozen, get_all)]
pub struct Registration {
    /// `base_from_object`, (4, 4): maps object points into the base frame. For `affine` the
    /// upper-left block is the fitted linear map, not necessarily a rotation (see `polar`).
    pub transform: Py<PyAny>,
    /// `rigid`, `similarity`, `affine` or `three-point`.
    pub method: String,
    /// Residuals `base_i - T object_i`, (n, 3).
    pub residuals: Py<PyAny>,
    /// Their norms, (n,).
    pub residual_norms: Py<PyAny>,
    /// RMS of the residual norms.
    pub rms_m: f64,
    /// Largest residual norm.
    pub max_m: f64,
    /// Residual of each pair under the fit without it, (n,); NaN where that fit is not
    /// determined (too few pairs left).
    pub leave_one_out_m: Py<PyAny>,
    /// Indices (0-based) of the pairs flagged as likely outliers.
    pub outliers: Vec<usize>,
    /// Non-fatal findings, as sentences.
    pub warnings: Vec<String>,
    /// Spread of the point sets: `source_spread_m`, `target_spread_m` (3,), `ratio`,
    /// `condition_number`.
    pub conditioning: Py<PyAny>,
    /// Polar decomposition of the linear part: `rotation` (3, 3), `singular_values` (3,),
    /// `determinant`, `orthonormality_error`, `distance_to_rotation`.
    pub polar: Py<PyAny>,
    /// Covariance of the fitted frame, (6, 6), SI (m^2, m rad, rad^2), order x, y, z, rx,
    /// ry, rz: a base-frame twist at the base origin (the same as the covariance of the
    /// base-frame correction `C`). `None` where no bound is computed (see
    /// `uncertainty_error`).
    pub covariance: Option<Py<PyAny>>,
    /// The measurement sigma the covariance uses, m per coordinate.
    pub sigma_m: Option<f64>,
    /// Where it comes from: `stated`, `residuals` or `residuals-over-stated`.
    pub sigma_source: Option<String>,
    /// 95 % bound of the rotation error of every pose moved by the fit, rad.
    pub rotation_95_rad: Option<f64>,
    /// With `targets`: the 95 % position bound of each target, (m,), m.
    pub target_bounds_m: Option<Py<PyAny>>,
    /// With `targets`: whether each lies outside the region of the measured points, (m,).
    pub target_extrapolated: Option<Py<PyAny>>,
    /// Why there is no covariance (three-point method, no residual degree of freedom).
    pub uncertainty_error: Option<String>,
}

#[pymethods]
impl Registration {
    fn __repr__(&self) -> String {
        format!(
            "Registration(method={:?}, rms_m={:.3e}, max_m={:.3e}, outliers={:?})",
            self.method, self.rms_m, self.max_m, self.outliers
        )
    }
}

/// Fits `base_from_object` from pairs (`base_pts[i]`, `object_pts[i]`), both (n, 3) in
/// metres. `method`: `rigid` (least squares rotation + translation, n >= 3, the normal
/// choice), `similarity` (+ uniform scale), `affine` (the 12-parameter linear regression,
/// n >= 4) or `three-point` (origin, +X point, XY-plane point; exactly 3 pairs).
#[pyfunction]
///
/// Error bars: `covariance` (6, 6) of the fitted frame from the residuals (or from
/// `sigma_m`, the stated noise of each measured coordinate, m), and with `targets` ((m, 3)
/// points in the base frame, e.g. corrected waypoints) the 95 % position bound of each
/// (`target_bounds_m`; the radius holding the error with 95 % probability) and whether it is
/// extrapolated; `rotation_95_rad` is the rotation bound of every pose.
#[pyo3(signature = (base_pts, object_pts, method="rigid", *, outlier_factor=3.0, outlier_floor_m=1e-6, ill_conditioned_ratio=0.02, degenerate_ratio=1e-6, sigma_m=None, targets=None))]
#[allow(clippy::too_many_arguments)]
pub fn register<'py>(
    py: Python<'py>,
    base_pts: ArrayIn<'py>,
    object_pts: ArrayIn<'py>,
    method: &str,
    outlier_factor: f64,
    outlier_floor_m: f64,
    ill_conditioned_ratio: f64,
    degenerate_ratio: f64,
    sigma_m: Option<f64>,
    targets: Option<ArrayIn<'py>>,
) -> PyResult<Registration> {
    let method: Method = method
        .parse()
        .map_err(|e: String| error(format!("method: {e}")))?;
    let base = convert::points(&base_pts.as_array(), "base_pts")?;
    let object = convert::points(&object_pts.as_array(), "object_pts")?;
    let options = FitOptions {
        outlier_factor,
        outlier_floor_m,
        ill_conditioned_ratio,
        degenerate_ratio,
        ..FitOptions::default()
    };
    let fit = py
        .detach(|| rs_register::<Base, Object>(method, &base, &object, &options))
        .map_err(error)?;
    let d = &fit.diagnostics;
    let targets = match &targets {
        Some(t) => Some(convert::points(&t.as_array(), "targets")?),
        None => None,
    };
    let uncertainty = FrameUncertainty::new(
        &fit,
        &base,
        &object,
        &UncertaintyOptions {
            measurement_sigma_m: sigma_m,
            ..UncertaintyOptions::default()
        },
    );
    let mut warnings: Vec<String> = d.warnings.iter().map(ToString::to_string).collect();
    let bars = ErrorBars::new(py, &uncertainty, targets.as_deref(), &mut warnings);
    let n = d.residuals.len();
    let residuals = Array2::from_shape_fn((n, 3), |(i, k)| d.residuals[i][k]);
    let conditioning = conditioning_dict(py, &d.conditioning)?;
    let polar = polar_dict(py, &fit.polar)?;
    Ok(Registration {
        transform: convert::matrix4_to_py(py, &fit.transform.to_matrix4())
            .into_any()
            .unbind(),
        method: fit.method.name().to_string(),
        residuals: residuals.into_pyarray(py).into_any().unbind(),
        residual_norms: PyArray1::from_slice(py, &d.residual_norms)
            .into_any()
            .unbind(),
        rms_m: d.rms_m,
        max_m: d.max_m,
        leave_one_out_m: PyArray1::from_iter(
            py,
            d.leave_one_out_m.iter().map(|v| v.unwrap_or(f64::NAN)),
        )
        .into_any()
        .unbind(),
        outliers: d.outliers.clone(),
        warnings,
        conditioning: conditioning.into_any().unbind(),
        polar: polar.into_any().unbind(),
        covariance: bars.covariance,
        sigma_m: bars.sigma_m,
        sigma_source: bars.sigma_source,
        rotation_95_rad: bars.rotation_95_rad,
        target_bounds_m: bars.bounds,
        target_extrapolated: bars.extrapolated,
        uncertainty_error: bars.uncertainty_error,
    })
}

/// The error bars of a fit as Python values (see [`Registration`]).
struct ErrorBars {
    /// The (6, 6) covariance of the frame.
    covariance: Option<Py<PyAny>>,
    /// The 95 % position bound of each target, (m,).
    bounds: Option<Py<PyAny>>,
    /// Whether each target is extrapolated, (m,).
    extrapolated: Option<Py<PyAny>>,
    /// The measurement sigma the covariance uses, m per coordinate.
    sigma_m: Option<f64>,
    /// Where the sigma comes from.
    sigma_source: Option<String>,
    /// The 95 % rotation bound of every pose moved by the fit, rad.
    rotation_95_rad: Option<f64>,
    /// Why there is no covariance.
    uncertainty_error: Option<String>,
}

impl ErrorBars {
    /// The covariance and the bounds of `targets` (base-frame points) from `uncertainty`,
    /// whose warnings are added to `warnings`; or why there is none.
    fn new(
        py: Python<'_>,
        uncertainty: &robocal_registration::Result<FrameUncertainty>,
        targets: Option<&[nalgebra::Point3<f64>]>,
        warnings: &mut Vec<String>,
    ) -> ErrorBars {
        match uncertainty {
            Ok(u) => {
                warnings.extend(u.warnings.iter().map(ToString::to_string));
                let c = u.covariance();
                let cov = Array2::from_shape_fn((6, 6), |(i, j)| c[(i, j)]);
                let per: Option<Vec<_>> =
                    targets.map(|t| t.iter().map(|p| u.target(&p.coords)).collect());
                ErrorBars {
                    covariance: Some(cov.into_pyarray(py).into_any().unbind()),
                    bounds: per.as_ref().map(|b| {
                        PyArray1::from_iter(py, b.iter().map(|b| b.position_95_m))
                            .into_any()
                            .unbind()
                    }),
                    extrapolated: per.as_ref().map(|b| {
                        PyArray1::from_iter(py, b.iter().map(|b| b.extrapolated))
                            .into_any()
                            .unbind()
                    }),
                    sigma_m: Some(u.sigma_m()),
                    sigma_source: Some(u.sigma_source().as_str().to_string()),
                    rotation_95_rad: Some(u.target(&Default::default()).rotation_95_rad),
                    uncertainty_error: None,
                }
            }
            Err(e) => ErrorBars {
                covariance: None,
                bounds: None,
                extrapolated: None,
                sigma_m: None,
                sigma_source: None,
                rotation_95_rad: None,
                uncertainty_error: Some(e.to_string()),
            },
        }
    }
}

/// `Registration.conditioning`: the spreads of the point sets, their ratio and the
/// condition number.
fn conditioning_dict<'py>(py: Python<'py>, c: &Conditioning) -> PyResult<Bound<'py, PyDict>> {
    let conditioning = PyDict::new(py);
    conditioning.set_item(
        "source_spread_m",
        PyArray1::from_slice(py, &c.source_spread_m),
    )?;
    conditioning.set_item(
        "target_spread_m",
        PyArray1::from_slice(py, &c.target_spread_m),
    )?;
    conditioning.set_item("ratio", c.ratio)?;
    conditioning.set_item("condition_number", c.condition_number)?;
    Ok(conditioning)
}

/// `Registration.polar`: the polar decomposition of the fit's linear part.
fn polar_dict<'py>(py: Python<'py>, p: &Polar) -> PyResult<Bound<'py, PyDict>> {
    let polar = PyDict::new(py);
    polar.set_item(
        "rotation",
        Array2::from_shape_fn((3, 3), |(r, k)| p.rotation.matrix()[(r, k)]).into_pyarray(py),
    )?;
    polar.set_item(
        "singular_values",
        PyArray1::from_slice(py, p.singular_values.as_slice()),
    )?;
    polar.set_item("determinant", p.determinant)?;
    polar.set_item("orthonormality_error", p.orthonormality_error)?;
    polar.set_item("distance_to_rotation", p.distance_to_rotation)?;
    Ok(polar)
}
