//! Fitting a transform to measured point pairs: rigid (Kabsch / Umeyama), similarity,
//! affine (the thesis's linear regression, eqs 3.2-3.7) and the three-point frame, each with
//! the same [`Diagnostics`].
//!
//! A *pair* is the same physical point seen in two frames: `to_points[i]` in the target frame
//! (e.g. measured with the robot in `{B}`) and `from_points[i]` in the source frame (e.g. the
//! work object's CAD coordinates). Every fit returns `to_from_from`, so that
//! `to_points[i] ~= T * from_points[i]`; residuals are `to_points[i] - T * from_points[i]`.

use std::fmt;

use nalgebra::{
    Isometry3, Matrix3, Matrix4, Point3, Rotation3, Translation3, UnitQuaternion, Vector3, Vector4,
};

use crate::error::{RegistrationError, Result, finite};
use crate::frame::{AffineTransform, Polar, Transform, polar_decomposition};

/// A fitting method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Method {
    /// Rotation + translation, least squares (Kabsch / Umeyama): `n >= 3` non-collinear pairs.
    Rigid,
    /// Rotation + translation + one uniform scale (Umeyama): `n >= 3` non-collinear pairs.
    Similarity,
    /// General 3x4 affine map, least squares (thesis eqs 3.2-3.7): `n >= 4` non-coplanar pairs.
    Affine,
    /// Frame through exactly three pairs: origin, a point on +X, a point in the XY plane.
    ThreePoint,
}

impl Method {
    /// The minimum number of pairs.
    pub fn min_points(self) -> usize {
        match self {
            Method::Affine => 4,
            _ => 3,
        }
    }

    /// The name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Method::Rigid => "rigid",
            Method::Similarity => "similarity",
            Method::Affine => "affine",
            Method::ThreePoint => "three-point",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "rigid" => Ok(Method::Rigid),
            "similarity" => Ok(Method::Similarity),
            "affine" => Ok(Method::Affine),
            "three-point" => Ok(Method::ThreePoint),
            other => Err(format!(
                "unknown method '{other}' (expected rigid, similarity, affine, three-point)"
            )),
        }
    }
}

/// Thresholds of the checks and diagnostics. The defaults suit robot-taught points in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Spread ratio (`sigma_2 / sigma_1` for collinearity, `sigma_3 / sigma_1` for
    /// coplanarity, see [`Conditioning`]) at or below which a point set is an error. Default
    /// `1e-6`.
    pub degenerate_ratio: f64,
    /// Spread ratio below which a warning is issued. Default `0.02` (e.g. 4 mm of depth over
    /// a 200 mm wide set of points for an affine fit).
    pub ill_conditioned_ratio: f64,
    /// Two source points closer than this (metres) are the same point: an error. Default
    /// `1e-9`. Average repeated measurements before fitting.
    pub duplicate_tolerance_m: f64,
    /// A pair is flagged as a likely outlier when its externally studentised residual
    /// `sqrt(|e_i| loo_i) = loo_i sqrt(1 - h_ii)` exceeds `outlier_factor * sqrt(3) * sigma_(-i)`,
    /// with `loo_i` its leave-one-out residual, `h_ii` its leverage and `sigma_(-i)` the
    /// per-coordinate residual standard deviation of the fit without it.
    /// Default `3` (a chance of about 1e-5 per pair for Gaussian noise).
    pub outlier_factor: f64,
    /// ... and exceeds this absolute floor (metres), so that exact data flags nothing.
    /// Default `1e-6`.
    pub outlier_floor_m: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            degenerate_ratio: 1e-6,
            ill_conditioned_ratio: 0.02,
            duplicate_tolerance_m: 1e-9,
            outlier_factor: 3.0,
            outlier_floor_m: 1e-6,
        }
    }
}

/// How well a point set determines the transform.
///
/// `spread_m[k]` is the RMS distance of the points from their centroid along the k-th
/// principal axis, largest first: `sigma_k = sqrt(lambda_k(C))`, `C = 1/n sum (p_i - c)(p_i - c)^T`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditioning {
    /// Principal spreads of the source points (metres), largest first.
    pub source_spread_m: [f64; 3],
    /// Principal spreads of the target points (metres), largest first.
    pub target_spread_m: [f64; 3],
    /// The ratio the method depends on, for the source set: `sigma_3 / sigma_1` (affine) or
    /// `sigma_2 / sigma_1` (rigid, similarity, three-point). 1 is ideal, 0 degenerate.
    pub ratio: f64,
    /// Condition number of the (centred) least-squares design matrix `[p_i - c, 1]` for the
    /// affine fit; `1 / ratio` for the other methods.
    pub condition_number: f64,
}

/// A non-fatal finding about a fit.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Warning {
    /// The point set is nearly collinear (rigid) or nearly coplanar (affine): the fit is
    /// sensitive to noise in the thin direction.
    IllConditioned {
        /// `"source"` or `"target"`.
        set: &'static str,
        /// The spread ratio (see [`Conditioning::ratio`]).
        ratio: f64,
        /// Which ratio: `"sigma2/sigma1"` or `"sigma3/sigma1"`.
        which: &'static str,
    },
    /// A pair whose leave-one-out residual stands out from the others.
    LikelyOutlier {
        /// Index of the pair (0-based).
        index: usize,
        /// Its leave-one-out residual (metres).
        leave_one_out_m: f64,
        /// Per-coordinate residual standard deviation of the fit without it (metres).
        sigma_without_m: f64,
    },
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Warning::IllConditioned { set, ratio, which } => write!(
                f,
                "ill-conditioned {set} point set: {which} = {ratio:.3e}; the fit is sensitive to noise"
            ),
            Warning::LikelyOutlier {
                index,
                leave_one_out_m,
                sigma_without_m,
            } => write!(
                f,
                "pair #{} is a likely outlier: leave-one-out residual {:.4} mm, while the other pairs fit with sigma {:.4} mm",
                index + 1,
                leave_one_out_m * 1e3,
                sigma_without_m * 1e3
            ),
        }
    }
}

/// What every fit reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostics {
    /// `to_points[i] - T * from_points[i]` (metres).
    pub residuals: Vec<Vector3<f64>>,
    /// Norms of the residuals (metres).
    pub residual_norms: Vec<f64>,
    /// `sqrt(1/n sum |r_i|^2)` (metres).
    pub rms_m: f64,
    /// `max |r_i|` (metres).
    pub max_m: f64,
    /// `|to_i - T_(-i) from_i|`, the residual of pair `i` under the fit to the other pairs
    /// (metres); `None` where the others cannot determine the transform (too few, degenerate,
    /// or the three-point method, which uses every point).
    pub leave_one_out_m: Vec<Option<f64>>,
    /// Indices of the pairs flagged as likely outliers (see [`FitOptions::outlier_factor`]).
    pub outliers: Vec<usize>,
    /// How well the point set determines the transform.
    pub conditioning: Conditioning,
    /// Non-fatal findings.
    pub warnings: Vec<Warning>,
}

/// A rigid or similarity fit.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidFit<To, From> {
    /// The rigid part `(R, t)`. With a scale, the full map is `s R p + t`
    /// ([`RigidFit::as_affine`]).
    pub transform: Transform<To, From>,
    /// The uniform scale `s` (exactly 1 for [`Method::Rigid`]).
    pub scale: f64,
    /// Residuals, leave-one-out, conditioning.
    pub diagnostics: Diagnostics,
}

impl<To, From> RigidFit<To, From> {
    /// The fitted map `p -> s R p + t` as an affine transform.
    pub fn as_affine(&self) -> AffineTransform<To, From> {
        let a = self.transform.to_affine();
        AffineTransform::new(a.linear() * self.scale, *a.translation())
            .unwrap_or_else(|_| self.transform.to_affine())
    }
}

/// An affine fit (thesis eqs 3.2-3.7).
#[derive(Debug, Clone, PartialEq)]
pub struct AffineFit<To, From> {
    /// The fitted map `p -> L p + t`.
    pub transform: AffineTransform<To, From>,
    /// How far `L` is from a rotation (nearest rotation, stretch, orthonormality error).
    pub polar: Polar,
    /// Residuals, leave-one-out, conditioning.
    pub diagnostics: Diagnostics,
}

/// A three-point frame fit.
#[derive(Debug, Clone, PartialEq)]
pub struct ThreePointFit<To, From> {
    /// The rigid transform through the three pairs.
    pub transform: Transform<To, From>,
    /// Residuals and conditioning (leave-one-out is `None`: every point is used).
    pub diagnostics: Diagnostics,
}

/// Any fit, for callers that choose the method at run time (e.g. a command line).
#[derive(Debug, Clone, PartialEq)]
pub struct Registration<To, From> {
    /// The method used.
    pub method: Method,
    /// The fitted map, as a general affine transform (rigid fits give an orthonormal `L`).
    pub transform: AffineTransform<To, From>,
    /// Polar decomposition of the linear part (trivial for rigid fits).
    pub polar: Polar,
    /// Residuals, leave-one-out, conditioning.
    pub diagnostics: Diagnostics,
}

/// Fits `to_from_from` with the chosen method.
///
/// # Errors
/// As the method's own function ([`fit_rigid`], [`fit_similarity`], [`fit_affine`],
/// [`fit_three_point`]).
pub fn register<To, From>(
    method: Method,
    to_points: &[Point3<f64>],
    from_points: &[Point3<f64>],
    options: &FitOptions,
) -> Result<Registration<To, From>> {
    let (transform, diagnostics) = match method {
        Method::Rigid | Method::Similarity => {
            let fit = fit_umeyama(method, to_points, from_points, options)?;
            (fit.as_affine(), fit.diagnostics)
        }
        Method::Affine => {
            let fit = fit_affine(to_points, from_points, options)?;
            (fit.transform, fit.diagnostics)
        }
        Method::ThreePoint => {
            let fit = fit_three_point(to_points, from_points, options)?;
            (fit.transform.to_affine(), fit.diagnostics)
        }
    };
    Ok(Registration {
        method,
        polar: transform.polar(),
        transform,
        diagnostics,
    })
}

/// Least-squares rigid transform (Kabsch / Umeyama):
/// `min_{R, t} sum |to_i - (R from_i + t)|^2`.
///
/// With centroids `c_t`, `c_f` and `M = sum (to_i - c_t)(from_i - c_f)^T = U S V^T`:
/// `R = U D V^T`, `D = diag(1, 1, sign det(U V^T))` (no reflections), `t = c_t - R c_f`.
///
/// # Errors
/// [`RegistrationError::MismatchedCounts`], [`RegistrationError::NonFinite`],
/// [`RegistrationError::TooFewPoints`] (`n < 3`), [`RegistrationError::DegeneratePoints`]
/// (duplicated or collinear source points, collinear target points).
///
/// ```
/// use robocal_registration::{fit_rigid, Base, FitOptions, Object};
/// use nalgebra::{Isometry3, Point3, Vector3};
/// use approx::assert_relative_eq;
/// let truth = Isometry3::new(Vector3::new(0.3, 0.2, 0.4), Vector3::new(0.1, -0.2, 2.3));
/// let object = [Point3::new(0.0, 0.0, 0.0), Point3::new(0.25, 0.0, 0.0),
///               Point3::new(0.0, 0.4, 0.0), Point3::new(0.1, 0.1, 0.05)];
/// let base: Vec<_> = object.iter().map(|p| truth * p).collect();
/// let fit = fit_rigid::<Base, Object>(&base, &object, &FitOptions::default())?;
/// assert_relative_eq!(fit.transform.to_matrix4(), truth.to_homogeneous(), epsilon = 1e-12);
/// assert!(fit.diagnostics.max_m < 1e-12);
/// # Ok::<(), robocal_registration::RegistrationError>(())
/// ```
pub fn fit_rigid<To, From>(
    to_points: &[Point3<f64>],
    from_points: &[Point3<f64>],
    options: &FitOptions,
) -> Result<RigidFit<To, From>> {
    fit_umeyama(Method::Rigid, to_points, from_points, options)
}

/// Least-squares similarity transform (Umeyama 1991): as [`fit_rigid`] plus a uniform scale
/// `s = tr(D S) / sum |from_i - c_f|^2`, `t = c_t - s R c_f`.
///
/// # Errors
/// As [`fit_rigid`].
pub fn fit_similarity<To, From>(
    to_points: &[Point3<f64>],
    from_points: &[Point3<f64>],
    options: &FitOptions,
) -> Result<RigidFit<To, From>> {
    fit_umeyama(Method::Similarity, to_points, from_points, options)
}

/// Least-squares affine map, the regression of thesis eqs 3.2-3.7: 12 unknowns
/// `[n o a r]` of `to = L from + t`, minimising `sum |to_i - (L from_i + t)|^2`.
///
/// The thesis solves the normal equations `H x = b` with `H = A^T A`; squaring the condition
/// number that way is avoidable, so this solves `A X = B` by Householder QR (faer) on the
/// `n x 4` design matrix `A = [from_i - c_f, 1]` (the thesis's matrix with the origin moved to
/// the centroid, which leaves the solution unchanged and the conditioning better). The
/// leave-one-out residuals are exact and need no refits: `e_(-i) = e_i / (1 - h_ii)` with the
/// leverage `h_ii = |R^-T a_i|^2`.
///
/// # Errors
/// [`RegistrationError::MismatchedCounts`], [`RegistrationError::NonFinite`],
/// [`RegistrationError::TooFewPoints`] (`n < 4`), [`RegistrationError::DegeneratePoints`]
/// (duplicated or coplanar source points).
pub fn fit_affine<To, From>(
    to_points: &[Point3<f64>],
    from_points: &[Point3<f64>],
    options: &FitOptions,
) -> Result<AffineFit<To, From>> {
    let method = Method::Affine;
    let checked = validate(method, to_points, from_points, options)?;
    let n = to_points.len();
    let (c_f, c_t) = (checked.source_centroid, checked.target_centroid);
    let design = faer::Mat::<f64>::from_fn(n, 4, |i, j| {
        if j == 3 {
            1.0
        } else {
            from_points[i][j] - c_f[j]
        }
    });
    let rhs = faer::Mat::<f64>::from_fn(n, 3, |i, j| to_points[i][j] - c_t[j]);
    let qr = design.qr();
    let solution = {
        use faer::prelude::SolveLstsq;
        qr.solve_lstsq(&rhs)
    };
    let mut linear = Matrix3::zeros();
    for r in 0..3 {
        for c in 0..3 {
            // Row c of X holds the coefficient of coordinate c for output r.
            linear[(r, c)] = solution[(c, r)];
        }
    }
    let offset = Vector3::new(solution[(3, 0)], solution[(3, 1)], solution[(3, 2)]);
    let translation = c_t + offset - linear * c_f;
    let transform = AffineTransform::new(linear, translation)?;

    // The 4x4 triangular factor gives leverages and the design's condition number.
    let r_thin = qr.thin_R();
    let r = Matrix4::from_fn(|i, j| if i <= j { r_thin[(i, j)] } else { 0.0 });
    let r_svd = r.singular_values();
    let condition_number = r_svd.max() / r_svd.min();
    let residuals: Vec<Vector3<f64>> = to_points
        .iter()
        .zip(from_points)
        .map(|(t, f)| t - transform.transform_point(f))
        .collect();
    let r_t = r.transpose();
    let leave_one_out: Vec<Option<f64>> = (0..n)
        .map(|i| {
            let a = Vector4::new(
                from_points[i].x - c_f.x,
                from_points[i].y - c_f.y,
                from_points[i].z - c_f.z,
                1.0,
            );
            let z = r_t.solve_lower_triangular(&a)?;
            let one_minus_h = 1.0 - z.norm_squared();
            (one_minus_h > 1e-10).then(|| residuals[i].norm() / one_minus_h)
        })
        .collect();
    let mut conditioning = checked.conditioning;
    conditioning.condition_number = condition_number;
    let diagnostics = diagnostics(
        residuals,
        leave_one_out,
        conditioning,
        checked.warnings,
        12,
        options,
    );
    Ok(AffineFit {
        polar: transform.polar(),
        transform,
        diagnostics,
    })
}

/// The frame defined by three points given in the frame `To` (the method of ABB, KUKA and
/// Fanuc controllers): origin `o`, a point `x` on the +X axis, a point `y` in the XY plane on
/// the +Y side. Returns `to_from_frame`:
///
/// `e_x = (x - o) / |x - o|`, `e_z = e_x x (y - o) / |...|`, `e_y = e_z x e_x`,
/// `R = [e_x e_y e_z]`, `t = o`.
///
/// # Errors
/// [`RegistrationError::NonFinite`]; [`RegistrationError::DegeneratePoints`] when the points
/// coincide or are collinear (the sine of the angle at the origin below `1e-9`).
///
/// ```
/// use robocal_registration::{frame_from_three_points, Base, Object};
/// use nalgebra::Point3;
/// let base_from_object = frame_from_three_points::<Base, Object>(
///     &Point3::new(0.5, 0.0, 0.1), &Point3::new(0.5, 0.3, 0.1), &Point3::new(0.2, 0.0, 0.1))?;
/// // +X of the object points along +Y of the base, +Y of the object along -X of the base.
/// let p = base_from_object.transform_point(&Point3::new(0.1, 0.2, 0.0));
/// assert!((p - Point3::new(0.3, 0.1, 0.1)).norm() < 1e-12);
/// # Ok::<(), robocal_registration::RegistrationError>(())
/// ```
pub fn frame_from_three_points<To, F>(
    origin: &Point3<f64>,
    on_x: &Point3<f64>,
    in_xy: &Point3<f64>,
) -> Result<Transform<To, F>> {
    for (name, p) in [("origin", origin), ("on_x", on_x), ("in_xy", in_xy)] {
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            finite(|| format!("{name}.{axis}"), p[k])?;
        }
    }
    let dx = on_x - origin;
    let dy = in_xy - origin;
    let scale = dx.norm().max(dy.norm());
    if dx.norm() <= 1e-12 * scale.max(1.0) || scale == 0.0 {
        return Err(RegistrationError::DegeneratePoints {
            set: "target",
            reason: "the origin and the point on +X coincide".into(),
        });
    }
    let e_x = dx / dx.norm();
    let normal = e_x.cross(&dy);
    if normal.norm() <= 1e-9 * dy.norm() || dy.norm() == 0.0 {
        return Err(RegistrationError::DegeneratePoints {
            set: "target",
            reason: format!(
                "the three points are collinear (sine of the angle at the origin {:.3e})",
                normal.norm() / dy.norm().max(f64::MIN_POSITIVE)
            ),
        });
    }
    let e_z = normal / normal.norm();
    let e_y = e_z.cross(&e_x);
    let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[e_x, e_y, e_z]));
    Ok(Transform::from_isometry(Isometry3::from_parts(
        Translation3::from(origin.coords),
        UnitQuaternion::from_rotation_matrix(&rotation),
    )))
}

/// The three-point method for exactly three pairs: the frame through the target points
/// composed with the inverse of the frame through the source points,
/// `to_from_from = F(to_1, to_2, to_3) * F(from_1, from_2, from_3)^-1` (see
/// [`frame_from_three_points`]). When the source points are the canonical ones (origin, on
/// +X, in the XY plane) this is exactly the controller's frame definition. It trusts the
/// first point fully and the second one's direction; it does not average noise.
///
/// # Errors
/// [`RegistrationError::MismatchedCounts`], [`RegistrationError::NonFinite`],
/// [`RegistrationError::TooFewPoints`], [`RegistrationError::TooManyPoints`],
/// [`RegistrationError::DegeneratePoints`].
pub fn fit_three_point<To, From>(
    to_points: &[Point3<f64>],
    from_points: &[Point3<f64>],
    options: &FitOptions,
) -> Result<ThreePointFit<To, From>> {
    let method = Method::ThreePoint;
    if to_points.len() == from_points.len() && to_points.len() > 3 {
        return Err(RegistrationError::TooManyPoints {
            method,
            allowed: 3,
            got: to_points.len(),
        });
    }
    let checked = validate(method, to_points, from_points, options)?;
    struct Local;
    let to_from_local: Transform<To, Local> =
        frame_from_three_points(&to_points[0], &to_points[1], &to_points[2])?;
    let from_from_local: Transform<From, Local> = frame_from_three_points(
        &from_points[0],
        &from_points[1],
        &from_points[2],
    )
    .map_err(|e| match e {
        RegistrationError::DegeneratePoints { reason, .. } => RegistrationError::DegeneratePoints {
            set: "source",
            reason,
        },
        other => other,
    })?;
    let transform = to_from_local * from_from_local.inverse();
    let residuals: Vec<Vector3<f64>> = to_points
        .iter()
        .zip(from_points)
        .map(|(t, f)| t - transform.transform_point(f))
        .collect();
    let diagnostics = diagnostics(
        residuals,
        vec![None; 3],
        checked.conditioning,
        checked.warnings,
        6,
        options,
    );
    Ok(ThreePointFit {
        transform,
        diagnostics,
    })
}

/// A named point list with its principal spreads.
type PointSet<'a> = (&'static str, &'a [Point3<f64>], [f64; 3]);

struct Checked {
    source_centroid: Vector3<f64>,
    target_centroid: Vector3<f64>,
    conditioning: Conditioning,
    warnings: Vec<Warning>,
}

fn centroid(points: &[Point3<f64>]) -> Vector3<f64> {
    let sum = points
        .iter()
        .fold(Vector3::zeros(), |acc, p| acc + p.coords);
    sum / points.len() as f64
}

/// Principal RMS spreads, largest first: `sqrt` of the eigenvalues of the covariance.
fn spreads(points: &[Point3<f64>], c: &Vector3<f64>) -> [f64; 3] {
    let mut cov = Matrix3::zeros();
    for p in points {
        let d = p.coords - c;
        cov += d * d.transpose();
    }
    cov /= points.len() as f64;
    let mut eig: Vec<f64> = cov
        .symmetric_eigenvalues()
        .iter()
        .map(|l| l.max(0.0).sqrt())
        .collect();
    eig.sort_by(|a, b| b.total_cmp(a));
    [eig[0], eig[1], eig[2]]
}

/// The first pair of points closer than `tol`, in O(n log n) (sort by x, sweep).
fn find_duplicate(points: &[Point3<f64>], tol: f64) -> Option<(usize, usize)> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| points[a].x.total_cmp(&points[b].x));
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if points[j].x - points[i].x > tol {
                break;
            }
            if (points[j] - points[i]).norm() <= tol {
                return Some((i.min(j), i.max(j)));
            }
        }
    }
    None
}

fn validate(
    method: Method,
    to_points: &[Point3<f64>],
    from_points: &[Point3<f64>],
    options: &FitOptions,
) -> Result<Checked> {
    if to_points.len() != from_points.len() {
        return Err(RegistrationError::MismatchedCounts {
            to: to_points.len(),
            from: from_points.len(),
        });
    }
    for (name, points) in [("to_points", to_points), ("from_points", from_points)] {
        for (i, p) in points.iter().enumerate() {
            for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                finite(|| format!("{name}[{i}].{axis}"), p[k])?;
            }
        }
    }
    let n = to_points.len();
    if n < method.min_points() {
        return Err(RegistrationError::TooFewPoints {
            method,
            needed: method.min_points(),
            got: n,
        });
    }
    let source_centroid = centroid(from_points);
    let target_centroid = centroid(to_points);
    let source_spread_m = spreads(from_points, &source_centroid);
    let target_spread_m = spreads(to_points, &target_centroid);
    let mut warnings = Vec::new();

    // Which sets must be non-degenerate: the rotation of a rigid fit needs both sets
    // non-collinear (the cross-covariance must have rank >= 2); an affine fit only needs the
    // source set to span 3-D (a degenerate target set just gives a singular L).
    let (which, k) = if method == Method::Affine {
        ("sigma3/sigma1", 2)
    } else {
        ("sigma2/sigma1", 1)
    };
    let sets: &[PointSet<'_>] = if method == Method::Affine {
        &[("source", from_points, source_spread_m)]
    } else {
        &[
            ("source", from_points, source_spread_m),
            ("target", to_points, target_spread_m),
        ]
    };
    for &(set, points, spread) in sets {
        if let Some((i, j)) = find_duplicate(points, options.duplicate_tolerance_m) {
            return Err(RegistrationError::DegeneratePoints {
                set,
                reason: format!(
                    "pairs #{} and #{} have the same {set} point ({:.3e} m apart); average repeated measurements first",
                    i + 1,
                    j + 1,
                    (points[i] - points[j]).norm()
                ),
            });
        }
        let ratio = spread[k] / spread[0];
        if spread[0] == 0.0 || ratio <= options.degenerate_ratio {
            let shape = if k == 1 { "collinear" } else { "coplanar" };
            return Err(RegistrationError::DegeneratePoints {
                set,
                reason: format!(
                    "the points are {shape} ({which} = {ratio:.3e}, spreads {:.3e}, {:.3e}, {:.3e} m); {method} registration needs them {}",
                    spread[0],
                    spread[1],
                    spread[2],
                    if k == 1 {
                        "not on one line"
                    } else {
                        "not in one plane"
                    }
                ),
            });
        }
        if ratio < options.ill_conditioned_ratio {
            warnings.push(Warning::IllConditioned { set, ratio, which });
        }
    }
    let ratio = source_spread_m[k] / source_spread_m[0];
    Ok(Checked {
        source_centroid,
        target_centroid,
        conditioning: Conditioning {
            source_spread_m,
            target_spread_m,
            ratio,
            condition_number: 1.0 / ratio,
        },
        warnings,
    })
}

fn diagnostics(
    residuals: Vec<Vector3<f64>>,
    leave_one_out_m: Vec<Option<f64>>,
    conditioning: Conditioning,
    mut warnings: Vec<Warning>,
    n_params: usize,
    options: &FitOptions,
) -> Diagnostics {
    let residual_norms: Vec<f64> = residuals.iter().map(|r| r.norm()).collect();
    let n = residual_norms.len().max(1) as f64;
    let rms_m = (residual_norms.iter().map(|r| r * r).sum::<f64>() / n).sqrt();
    let max_m = residual_norms.iter().copied().fold(0.0, f64::max);
    // Externally studentised: the residual sum of squares without pair i is
    // SSE - |e_i|^2 / (1 - h_ii) = SSE - |e_i| * loo_i, exact for the (linear) affine fit and
    // its first-order form for the rigid ones.
    let sse: f64 = residual_norms.iter().map(|r| r * r).sum();
    let dof = 3.0 * (residual_norms.len() as f64 - 1.0) - n_params as f64;
    let mut outliers = Vec::new();
    if dof >= 1.0 {
        for (index, loo) in leave_one_out_m.iter().enumerate() {
            let Some(l) = *loo else { continue };
            let sse_without = (sse - residual_norms[index] * l).max(0.0);
            let sigma_without_m = (sse_without / dof).sqrt();
            // The leave-one-out residual has variance sigma^2 / (1 - h_ii) per coordinate, and
            // 1 - h_ii = |e_i| / loo_i, so the studentised size is sqrt(|e_i| loo_i) / sigma.
            let studentised = (residual_norms[index] * l).sqrt();
            if studentised > options.outlier_factor * 3f64.sqrt() * sigma_without_m
                && l > options.outlier_floor_m
            {
                outliers.push(index);
                warnings.push(Warning::LikelyOutlier {
                    index,
                    leave_one_out_m: l,
                    sigma_without_m,
                });
            }
        }
    }
    Diagnostics {
        residuals,
        residual_norms,
        rms_m,
        max_m,
        leave_one_out_m,
        outliers,
        conditioning,
        warnings,
    }
}

/// Rotation and scale of the Umeyama solution for a cross-covariance `m` and source variance
/// `var_f` (sum of squared distances from the centroid).
fn umeyama_rotation_scale(m: &Matrix3<f64>, var_f: f64, with_scale: bool) -> (Matrix3<f64>, f64) {
    let polar = polar_decomposition(m);
    let r = *polar.rotation.matrix();
    let scale = if with_scale {
        (r.transpose() * m).trace() / var_f
    } else {
        1.0
    };
    (r, scale)
}

fn fit_umeyama<To, From>(
    method: Method,
    to_points: &[Point3<f64>],
    from_points: &[Point3<f64>],
    options: &FitOptions,
) -> Result<RigidFit<To, From>> {
    let checked = validate(method, to_points, from_points, options)?;
    let with_scale = method == Method::Similarity;
    let n = to_points.len();
    let (c_f, c_t) = (checked.source_centroid, checked.target_centroid);
    let mut m = Matrix3::zeros();
    let mut var_f = 0.0;
    for (t, f) in to_points.iter().zip(from_points) {
        let (dt, df) = (t.coords - c_t, f.coords - c_f);
        m += dt * df.transpose();
        var_f += df.norm_squared();
    }
    let (r, scale) = umeyama_rotation_scale(&m, var_f, with_scale);
    let translation = c_t - scale * r * c_f;
    let rotation = Rotation3::from_matrix_unchecked(r);
    let transform = Transform::from_isometry(Isometry3::from_parts(
        Translation3::from(translation),
        UnitQuaternion::from_rotation_matrix(&rotation),
    ));
    let residuals: Vec<Vector3<f64>> = to_points
        .iter()
        .zip(from_points)
        .map(|(t, f)| t.coords - (scale * r * f.coords + translation))
        .collect();

    // Leave-one-out by downdating the centred sums, O(1) per pair plus one 3x3 SVD:
    // removing pair i moves the centroids to (n c - p_i) / (n - 1) and changes the centred
    // sums by -n/(n-1) times the outer product of the pair's deviations.
    let leave_one_out: Vec<Option<f64>> = (0..n)
        .map(|i| {
            if n - 1 < method.min_points() {
                return None;
            }
            let k = n as f64 / (n as f64 - 1.0);
            let (dt, df) = (to_points[i].coords - c_t, from_points[i].coords - c_f);
            let m_i = m - k * dt * df.transpose();
            let var_i = var_f - k * df.norm_squared();
            let sv = m_i.singular_values();
            let mut s = [sv[0], sv[1], sv[2]];
            s.sort_by(|a, b| b.total_cmp(a));
            if s[0] <= 0.0 || s[1] <= options.degenerate_ratio.powi(2) * s[0] || var_i <= 0.0 {
                return None;
            }
            let c_f_i = (c_f * n as f64 - from_points[i].coords) / (n as f64 - 1.0);
            let c_t_i = (c_t * n as f64 - to_points[i].coords) / (n as f64 - 1.0);
            let (r_i, s_i) = umeyama_rotation_scale(&m_i, var_i, with_scale);
            let t_i = c_t_i - s_i * r_i * c_f_i;
            Some((to_points[i].coords - (s_i * r_i * from_points[i].coords + t_i)).norm())
        })
        .collect();
    let diagnostics = diagnostics(
        residuals,
        leave_one_out,
        checked.conditioning,
        checked.warnings,
        if with_scale { 7 } else { 6 },
        options,
    );
    Ok(RigidFit {
        transform,
        scale,
        diagnostics,
    })
}
