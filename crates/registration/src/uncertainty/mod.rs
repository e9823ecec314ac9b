//! How far a corrected target may be from the truth: the covariance of a registered frame
//! and the 95 % bounds it gives every target, where the measured points leave the targets
//! extrapolated, which degree of freedom the point set leaves weak, and where one more
//! measured point would help most.
//!
//! # Model
//!
//! Every measured point `to_i` (the robot's reading) is the true point plus independent
//! Gaussian noise of the same standard deviation `sigma` in each coordinate; the points in the
//! source frame (`from_i`, the CAD coordinates) are exact. The fit is linearised about its
//! solution: a small change `theta` of its parameters moves a point `p` of the target frame by
//! `dp = B(p) theta` and turns every pose by `dphi = S theta` (base-frame, left: `exp(dphi) R`):
//!
//! - rigid (`k = 6`): `theta = [rho, phi]`, a twist about the centroid `c` of the fitted points,
//!   `B(p) = [I, -[p - c]x]`, `S = [0, I]`;
//! - similarity (`k = 7`): plus a relative scale `ds` about `c`, `B(p) = [I, -[p - c]x, p - c]`;
//! - affine (`k = 12`): `theta = [vec dL, dt]` with `p = L (u - c_u) + t_c` (`u` the source
//!   point of `p`), `B(p) = [(u - c_u)^T (x) I, I]`; the orientation follows the polar factor
//!   `R` of `L = R P`, whose first-order change is `dphi = R (tr(P) I - P)^-1 vee(R^T dL - dL^T R)`.
//!
//! The residual of pair `i` has the Jacobian `B(q_i)` at its fitted point `q_i = T from_i`,
//! so the information matrix is `N = sum_i B(q_i)^T B(q_i)` and the covariance of the
//! parameters `Cov(theta) = sigma^2 N^-1` (Cholesky). `sigma^2` is the stated one, or
//! `RSS / (3n - k)` from the residuals. A target's position error has the covariance
//! `Sigma_p = B(p) Cov(theta) B(p)^T`, its rotation error `Sigma_r = S Cov(theta) S^T`.
//!
//! # The 95 % bound
//!
//! The bound is the radius `r` of the ball that holds the error vector with probability 95 %:
//! `P(|dp| <= r) = 0.95`. `|dp|^2` is a weighted sum of chi-square variables, weights the
//! eigenvalues `lambda_j` of `Sigma_p`; it is approximated by a scaled chi-square with the same
//! mean and variance (Welch-Satterthwaite: `|dp|^2 ~ g chi^2_h`, `g = sum lambda^2 / sum
//! lambda`, `h = (sum lambda)^2 / sum lambda^2`), which is exact when the error is isotropic
//! (`h = 3`) or along one line (`h = 1`). With `sigma` estimated from `nu = 3n - k` residual
//! degrees of freedom the estimate's own scatter is included: `|dp|^2 / (g_hat) ~ h F(h, nu)`
//! (the estimate is independent of the fitted parameters in the linear model). So
//! `r = sqrt(g q)` with `q` the 0.95 quantile of `chi^2_h` or `h F(h, nu)`. The same for the
//! rotation bound (the angle of the rotation error, radians). The coverage and the tightness
//! of this bound are measured over random cells in the crate's tests and benchmark.

pub(crate) mod quantile;
pub mod simulation;

use std::fmt;

use nalgebra::{DMatrix, Matrix3, Matrix6, Point3, Vector3};

use crate::error::{RegistrationError, Result};
use crate::fit::{Method, Registration};
use crate::frame::polar_decomposition;

/// The confidence of every bound: 95 %.
pub const CONFIDENCE: f64 = 0.95;

/// Default margin of the measured region, as a fraction of its largest extent (10 %).
pub const DEFAULT_EXTRAPOLATION_MARGIN: f64 = 0.1;

/// Default ratio of the weakest to the strongest lever arm (or spread) below which a degree
/// of freedom is reported as weak (0.1).
pub const DEFAULT_WEAK_RATIO: f64 = 0.1;

/// Default significance of the test of the residuals against a stated sigma (0.001: a
/// correct sigma draws the warning once in a thousand registrations).
pub const DEFAULT_CONSISTENCY_ALPHA: f64 = 0.001;

/// At most this many targets are tried as the next measured point (evenly spaced along the
/// list), and at most [`MAX_SUGGESTION_EVALUATED`] targets are scored per candidate.
pub const MAX_SUGGESTION_CANDIDATES: usize = 256;

/// See [`MAX_SUGGESTION_CANDIDATES`].
pub const MAX_SUGGESTION_EVALUATED: usize = 1024;

/// How the bounds are computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UncertaintyOptions {
    /// The measurement noise, standard deviation per coordinate, metres (the cell's
    /// `measurement_sigma_mm`). `None`: estimated from the residuals.
    pub measurement_sigma_m: Option<f64>,
    /// Margin of the measured region as a fraction of its largest extent
    /// ([`DEFAULT_EXTRAPOLATION_MARGIN`]).
    pub extrapolation_margin: f64,
    /// See [`DEFAULT_WEAK_RATIO`].
    pub weak_ratio: f64,
    /// See [`DEFAULT_CONSISTENCY_ALPHA`].
    pub consistency_alpha: f64,
}

impl Default for UncertaintyOptions {
    fn default() -> Self {
        Self {
            measurement_sigma_m: None,
            extrapolation_margin: DEFAULT_EXTRAPOLATION_MARGIN,
            weak_ratio: DEFAULT_WEAK_RATIO,
            consistency_alpha: DEFAULT_CONSISTENCY_ALPHA,
        }
    }
}

/// Where the `sigma` of the bounds comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SigmaSource {
    /// The stated measurement sigma.
    Stated,
    /// Estimated from the residuals, `RSS / (3n - k)`.
    Residuals,
    /// A sigma was stated, but the residuals are too large for it (see
    /// [`UncertaintyWarning::ResidualLargeAgainstSigma`]): the estimate from the residuals is
    /// used instead, so that the bound is not too small.
    ResidualsOverStated,
}

impl SigmaSource {
    /// The name used in JSON: `stated`, `residuals`, `residuals-over-stated`.
    pub fn as_str(self) -> &'static str {
        match self {
            SigmaSource::Stated => "stated",
            SigmaSource::Residuals => "residuals",
            SigmaSource::ResidualsOverStated => "residuals-over-stated",
        }
    }
}

impl fmt::Display for SigmaSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A finding about the uncertainty of a fit, with its likely cause and fix in its message.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum UncertaintyWarning {
    /// The rotation about `axis` is poorly determined: the points are close to a line along it.
    WeakRotation {
        /// The axis (unit vector, target frame).
        axis: Vector3<f64>,
        /// RMS distance of the points from that axis through their centroid, m.
        lever_arm_m: f64,
        /// The largest such lever arm (about the best-determined axis), m.
        largest_lever_arm_m: f64,
        /// 1-sigma of the rotation about `axis`, rad.
        rotation_sigma_rad: f64,
    },
    /// (Affine) the map along `direction` is poorly determined: the points are close to a
    /// plane normal to it.
    WeakDirection {
        /// The direction (unit vector, source frame).
        direction: Vector3<f64>,
        /// RMS spread of the points along it, m.
        spread_m: f64,
        /// The largest RMS spread, m.
        largest_spread_m: f64,
    },
    /// The residuals are larger than a stated sigma allows (chi-square test).
    ResidualLargeAgainstSigma {
        /// The stated sigma, m.
        stated_sigma_m: f64,
        /// The sigma the residuals give, m.
        estimated_sigma_m: f64,
        /// `RSS / sigma^2`.
        chi_square: f64,
        /// Its `1 - alpha` quantile for `dof` degrees of freedom.
        limit: f64,
        /// `3n - k`.
        dof: usize,
    },
}

impl fmt::Display for UncertaintyWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            UncertaintyWarning::WeakRotation {
                axis,
                lever_arm_m,
                largest_lever_arm_m,
                rotation_sigma_rad,
            } => write!(
                f,
                "weak rotation about axis ({:.3}, {:.3}, {:.3}): the measured points are within {:.2} mm (RMS) of a line along it (against {:.1} mm about the best axis, ratio {:.3}); 1-sigma rotation about it {:.4} deg. Likely cause: points taught along one edge. Fix: measure a point well off that line",
                axis.x,
                axis.y,
                axis.z,
                lever_arm_m * 1e3,
                largest_lever_arm_m * 1e3,
                lever_arm_m / largest_lever_arm_m,
                rotation_sigma_rad.to_degrees()
            ),
            UncertaintyWarning::WeakDirection {
                direction,
                spread_m,
                largest_spread_m,
            } => write!(
                f,
                "weak affine direction ({:.3}, {:.3}, {:.3}) (object frame): the points spread only {:.2} mm (RMS) along it against {:.1} mm (ratio {:.3}), so the affine map's stretch along it is poorly determined. Likely cause: all points on one face. Fix: measure points at another height, or use the rigid method",
                direction.x,
                direction.y,
                direction.z,
                spread_m * 1e3,
                largest_spread_m * 1e3,
                spread_m / largest_spread_m
            ),
            UncertaintyWarning::ResidualLargeAgainstSigma {
                stated_sigma_m,
                estimated_sigma_m,
                chi_square,
                limit,
                dof,
            } => write!(
                f,
                "registration residual too large for the stated measurement sigma {:.4} mm: the residuals give {:.4} mm (RSS/sigma^2 = {:.1} > {:.1}, the 99.9 % limit for {} degrees of freedom). Likely cause: a point taught with another tool or on the wrong feature, the wrong CAD coordinates, or a sigma stated too small. Fix: check the pairs with the largest leave-one-out residuals; the bounds use the residuals' sigma",
                stated_sigma_m * 1e3,
                estimated_sigma_m * 1e3,
                chi_square,
                limit,
                dof
            ),
        }
    }
}

/// The bound of one target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetBound {
    /// Radius of the ball holding the position error with 95 % probability, m.
    pub position_95_m: f64,
    /// Bound of the rotation error angle, 95 %, rad.
    pub rotation_95_rad: f64,
    /// The target lies outside the measured region grown by its margin.
    pub extrapolated: bool,
    /// Distance from the grown measured region, m (0 inside).
    pub outside_m: f64,
    /// Covariance of the position error, m^2 (target frame).
    pub position_covariance_m2: Matrix3<f64>,
}

/// The measured region: the box spanned by the fitted points along their principal axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasuredRegion {
    /// Centroid of the fitted points (target frame), m.
    pub centroid: Vector3<f64>,
    /// Principal axes (columns, unit vectors), largest extent first.
    pub axes: Matrix3<f64>,
    /// Lower and upper coordinate of the points along each axis, relative to the centroid, m.
    pub lower_m: Vector3<f64>,
    /// See `lower_m`.
    pub upper_m: Vector3<f64>,
    /// The margin added on every side, m.
    pub margin_m: f64,
    /// RMS spread of the points along each axis, m.
    pub spread_m: Vector3<f64>,
}

impl MeasuredRegion {
    /// The region of `points` (any frame), grown on every side by `margin` times its largest
    /// extent.
    pub fn new(points: &[Vector3<f64>], margin: f64) -> MeasuredRegion {
        let n = points.len().max(1) as f64;
        let centroid = points.iter().fold(Vector3::zeros(), |a, p| a + p) / n;
        let mut scatter = Matrix3::zeros();
        for p in points {
            let d = p - centroid;
            scatter += d * d.transpose();
        }
        let eig = scatter.symmetric_eigen();
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        let axes = Matrix3::from_columns(&order.map(|i| eig.eigenvectors.column(i).into_owned()));
        let spread_m = Vector3::from(order.map(|i| (eig.eigenvalues[i].max(0.0) / n).sqrt()));
        let (mut lower, mut upper) = (Vector3::zeros(), Vector3::zeros());
        for (k, p) in points.iter().enumerate() {
            let local = axes.transpose() * (p - centroid);
            if k == 0 {
                (lower, upper) = (local, local);
            }
            lower = lower.inf(&local);
            upper = upper.sup(&local);
        }
        let largest = (upper - lower).max();
        MeasuredRegion {
            centroid,
            axes,
            lower_m: lower,
            upper_m: upper,
            margin_m: margin * largest,
            spread_m,
        }
    }

    /// RMS spreads along the axes, largest first, m.
    pub fn rms_spread_m(&self) -> [f64; 3] {
        [self.spread_m.x, self.spread_m.y, self.spread_m.z]
    }

    /// The largest extent of the points (along the first axis), m.
    pub fn largest_extent_m(&self) -> f64 {
        (self.upper_m - self.lower_m).max()
    }

    /// Distance of `p` from the grown box (0 inside), m.
    pub fn distance_outside(&self, p: &Vector3<f64>) -> f64 {
        let local = self.axes.transpose() * (p - self.centroid);
        let mut sq = 0.0;
        for k in 0..3 {
            let lo = self.lower_m[k] - self.margin_m;
            let hi = self.upper_m[k] + self.margin_m;
            let e = if local[k] < lo {
                lo - local[k]
            } else if local[k] > hi {
                local[k] - hi
            } else {
                0.0
            };
            sq += e * e;
        }
        sq.sqrt()
    }
}

/// Where one more measured point reduces the worst bound most.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NextPoint {
    /// Index of the target to measure (into the list handed to
    /// [`FrameUncertainty::suggest_next_point`]).
    pub index: usize,
    /// Largest position bound of the targets now, m.
    pub worst_before_m: f64,
    /// Largest position bound with the point added, m (the same sigma assumed).
    pub worst_after_m: f64,
}

/// The covariance of a registered frame and what it implies for targets.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameUncertainty {
    method: Method,
    sigma_m: f64,
    sigma_source: SigmaSource,
    dof: usize,
    /// Information matrix `N` (without `sigma^2`), k x k.
    information: DMatrix<f64>,
    /// `sigma^2 N^-1`, k x k.
    parameter_covariance: DMatrix<f64>,
    /// Rotation Jacobian `S`, 3 x k.
    rotation_jacobian: DMatrix<f64>,
    /// Centroid of the fitted points (target frame).
    centroid: Vector3<f64>,
    /// Affine only: `u = inverse_linear (p - translation)`, centred by `source_centroid`.
    affine: Option<AffineParts>,
    rotation_95_rad: f64,
    region: MeasuredRegion,
    /// Findings about the point set and the residuals.
    pub warnings: Vec<UncertaintyWarning>,
    lever_arms_m: [f64; 3],
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct AffineParts {
    inverse_linear: Matrix3<f64>,
    translation: Vector3<f64>,
    source_centroid: Vector3<f64>,
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The radius bound of a zero-mean Gaussian error vector with covariance `cov`, see the
/// module docs.
fn radius_bound(cov: &Matrix3<f64>, dof: Option<f64>) -> f64 {
    let sym = (cov + cov.transpose()) * 0.5;
    let eig = sym.symmetric_eigenvalues();
    let (mut s1, mut s2) = (0.0, 0.0);
    for l in eig.iter() {
        let l = l.max(0.0);
        s1 += l;
        s2 += l * l;
    }
    if s1.is_nan() || s1 <= 0.0 || !s2.is_finite() {
        return 0.0;
    }
    let g = s2 / s1;
    let h = s1 * s1 / s2;
    (g * quantile::scaled_quantile(CONFIDENCE, h, dof)).sqrt()
}

fn cholesky_inverse(m: &DMatrix<f64>, what: &str) -> Result<DMatrix<f64>> {
    let n = m.nrows();
    let chol = m
        .clone()
        .cholesky()
        .ok_or_else(|| RegistrationError::NoUncertainty {
            reason: format!("the {what} is not positive definite (the points do not determine every degree of freedom)"),
        })?;
    Ok(chol.solve(&DMatrix::identity(n, n)))
}

/// The number of parameters `k` of a fit (rigid 6, similarity 7, affine 12); an error for
/// the three-point method, which constructs the frame instead of fitting it.
fn parameter_count(method: Method) -> Result<usize> {
    Ok(match method {
        Method::Rigid => 6,
        Method::Similarity => 7,
        Method::Affine => 12,
        _ => {
            return Err(RegistrationError::NoUncertainty {
                reason: format!(
                    "the {method} method constructs the frame from exactly three points; no bound is computed for it (use rigid with more points)"
                ),
            });
        }
    })
}

/// What an affine fit's position Jacobian needs: `A^-1`, the translation and the source
/// centroid (`None` for the other methods); an error when `A` is singular.
fn affine_parts(
    method: Method,
    linear: &Matrix3<f64>,
    translation: Vector3<f64>,
    source_centroid: Vector3<f64>,
) -> Result<Option<AffineParts>> {
    if method != Method::Affine {
        return Ok(None);
    }
    let inverse_linear = linear
        .try_inverse()
        .ok_or(RegistrationError::SingularTransform {
            determinant: linear.determinant(),
        })?;
    Ok(Some(AffineParts {
        inverse_linear,
        translation,
        source_centroid,
    }))
}

/// The rotation Jacobian `S` (3 x k) of a fit with the linear part `linear`: for an affine
/// fit the derivative of the polar rotation `R` of `A = R P` by the entries of `A`,
/// `omega = R (tr(P) I - P)^-1 vex(R^T E - E^T R)`; for the others the rotation parameters
/// themselves (columns 3..6).
fn rotation_jacobian(method: Method, k: usize, linear: &Matrix3<f64>) -> Result<DMatrix<f64>> {
    let polar = polar_decomposition(linear);
    let rotation = *polar.rotation.matrix();
    let mut rotation_jacobian = DMatrix::zeros(3, k);
    match method {
        Method::Affine => {
            let p_sym = rotation.transpose() * linear;
            let p_sym = (p_sym + p_sym.transpose()) * 0.5;
            let m = Matrix3::identity() * p_sym.trace() - p_sym;
            let m_inv = m
                .try_inverse()
                .ok_or_else(|| RegistrationError::NoUncertainty {
                    reason: "the polar factor of the affine map is degenerate".into(),
                })?;
            for j in 0..3 {
                for i in 0..3 {
                    let mut e = Matrix3::zeros();
                    e[(i, j)] = 1.0;
                    let w = rotation.transpose() * e - e.transpose() * rotation;
                    let v = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
                    let omega = rotation * (m_inv * v);
                    for r in 0..3 {
                        rotation_jacobian[(r, 3 * j + i)] = omega[r];
                    }
                }
            }
        }
        _ => {
            for r in 0..3 {
                rotation_jacobian[(r, 3 + r)] = 1.0;
            }
        }
    }
    Ok(rotation_jacobian)
}

impl FrameUncertainty {
    /// The uncertainty of `registration`, fitted to `to_points` / `from_points` (the same
    /// lists, in the same order).
    ///
    /// # Errors
    /// [`RegistrationError::NoUncertainty`] for the three-point method (a constructed frame,
    /// not a fit), for a fit without residual degrees of freedom and no stated sigma (affine
    /// with 4 pairs), or a stated sigma that is not a positive finite number;
    /// [`RegistrationError::MismatchedCounts`] when the lists do not match the fit.
    pub fn new<To, From>(
        registration: &Registration<To, From>,
        to_points: &[Point3<f64>],
        from_points: &[Point3<f64>],
        options: &UncertaintyOptions,
    ) -> Result<FrameUncertainty> {
        let method = registration.method;
        let n = from_points.len();
        if to_points.len() != n || registration.diagnostics.residuals.len() != n {
            return Err(RegistrationError::MismatchedCounts {
                to: to_points.len(),
                from: n,
            });
        }
        if let Some(s) = options.measurement_sigma_m
            && !(s.is_finite() && s > 0.0)
        {
            return Err(RegistrationError::NoUncertainty {
                reason: format!(
                    "the measurement sigma must be a positive number of metres, got {s}"
                ),
            });
        }
        let k = parameter_count(method)?;
        let linear = *registration.transform.linear();
        let translation = *registration.transform.translation();
        let fitted: Vec<Vector3<f64>> = from_points
            .iter()
            .map(|p| linear * p.coords + translation)
            .collect();
        let centroid = fitted.iter().fold(Vector3::zeros(), |a, p| a + p) / n.max(1) as f64;
        let source_centroid = from_points
            .iter()
            .fold(Vector3::zeros(), |a, p| a + p.coords)
            / n.max(1) as f64;
        let affine = affine_parts(method, &linear, translation, source_centroid)?;
        let mut this = FrameUncertainty {
            method,
            sigma_m: 0.0,
            sigma_source: SigmaSource::Residuals,
            dof: 0,
            information: DMatrix::zeros(k, k),
            parameter_covariance: DMatrix::zeros(k, k),
            rotation_jacobian: rotation_jacobian(method, k, &linear)?,
            centroid,
            affine,
            rotation_95_rad: 0.0,
            region: MeasuredRegion::new(&fitted, options.extrapolation_margin),
            warnings: Vec::new(),
            lever_arms_m: [0.0; 3],
        };
        this.information = this.information_matrix(&fitted);

        let rss: f64 = registration
            .diagnostics
            .residuals
            .iter()
            .map(|r| r.norm_squared())
            .sum();
        let dof = (3 * n).saturating_sub(k);
        this.dof = dof;
        let (sigma_m, sigma_source) = this.choose_sigma(options, rss, n, k)?;
        this.sigma_m = sigma_m;
        this.sigma_source = sigma_source;
        let inverse = cholesky_inverse(&this.information, "information matrix of the fit")?;
        this.parameter_covariance = inverse * (sigma_m * sigma_m);
        let rot_cov = this.rotation_covariance();
        this.rotation_95_rad = radius_bound(&rot_cov, this.bound_dof());
        this.observe(&fitted, from_points, &source_centroid, options.weak_ratio);
        Ok(this)
    }

    /// The sigma the bounds use and where it comes from: the residual estimate
    /// `sqrt(RSS / dof)`, the stated one, or the estimate when the residuals are too large for
    /// the stated one (`RSS / sigma^2` beyond the chi-square quantile at
    /// [`UncertaintyOptions::consistency_alpha`], with a warning); an error when there is
    /// neither (`self.dof` is zero and no sigma is stated).
    fn choose_sigma(
        &mut self,
        options: &UncertaintyOptions,
        rss: f64,
        n: usize,
        k: usize,
    ) -> Result<(f64, SigmaSource)> {
        let (method, dof) = (self.method, self.dof);
        let estimated = if dof > 0 {
            Some((rss / dof as f64).sqrt())
        } else {
            None
        };
        Ok(match (options.measurement_sigma_m, estimated) {
            (Some(stated), Some(est)) => {
                let chi_square = rss / (stated * stated);
                let limit =
                    quantile::scaled_quantile(1.0 - options.consistency_alpha, dof as f64, None);
                if chi_square > limit {
                    self.warnings
                        .push(UncertaintyWarning::ResidualLargeAgainstSigma {
                            stated_sigma_m: stated,
                            estimated_sigma_m: est,
                            chi_square,
                            limit,
                            dof,
                        });
                    (est, SigmaSource::ResidualsOverStated)
                } else {
                    (stated, SigmaSource::Stated)
                }
            }
            (Some(stated), None) => (stated, SigmaSource::Stated),
            (None, Some(est)) => (est, SigmaSource::Residuals),
            (None, None) => {
                return Err(RegistrationError::NoUncertainty {
                    reason: format!(
                        "{n} pairs leave no residual degree of freedom for the {method} fit's {k} parameters: state the measurement sigma, or measure more points"
                    ),
                });
            }
        })
    }

    /// The information matrix `N = sum B(q)^T B(q)` over the fitted points (k x k).
    fn information_matrix(&self, fitted: &[Vector3<f64>]) -> DMatrix<f64> {
        let k = self.information.nrows();
        let mut information = DMatrix::zeros(k, k);
        for q in fitted {
            let b = self.position_jacobian(q);
            information += b.transpose() * &b;
        }
        information
    }

    /// Degrees of freedom of the sigma used: `None` when it is the stated one.
    fn bound_dof(&self) -> Option<f64> {
        match self.sigma_source {
            SigmaSource::Stated => None,
            _ => Some(self.dof as f64),
        }
    }

    /// `B(p)`, 3 x k (see the module docs).
    fn position_jacobian(&self, p: &Vector3<f64>) -> DMatrix<f64> {
        let k = self.information.nrows();
        let mut b = DMatrix::zeros(3, k);
        match &self.affine {
            Some(a) => {
                let u = a.inverse_linear * (p - a.translation) - a.source_centroid;
                for j in 0..3 {
                    for i in 0..3 {
                        b[(i, 3 * j + i)] = u[j];
                    }
                }
                for i in 0..3 {
                    b[(i, 9 + i)] = 1.0;
                }
            }
            None => {
                let d = p - self.centroid;
                let s = skew(&d);
                for i in 0..3 {
                    b[(i, i)] = 1.0;
                    for j in 0..3 {
                        b[(i, 3 + j)] = -s[(i, j)];
                    }
                    if k == 7 {
                        b[(i, 6)] = d[i];
                    }
                }
            }
        }
        b
    }

    /// Weak degrees of freedom: the lever arms of the rotation (rigid, similarity) or the
    /// spreads of the source points (affine).
    fn observe(
        &mut self,
        fitted: &[Vector3<f64>],
        from_points: &[Point3<f64>],
        source_centroid: &Vector3<f64>,
        weak_ratio: f64,
    ) {
        let n = fitted.len().max(1) as f64;
        if self.affine.is_some() {
            let mut scatter = Matrix3::zeros();
            for p in from_points {
                let d = p.coords - source_centroid;
                scatter += d * d.transpose();
            }
            let eig = (scatter / n).symmetric_eigen();
            let (imin, imax) = min_max_index(&eig.eigenvalues);
            let spread = |i: usize| eig.eigenvalues[i].max(0.0).sqrt();
            self.lever_arms_m = sorted_desc([spread(0), spread(1), spread(2)]);
            if spread(imin) < weak_ratio * spread(imax) {
                self.warnings.push(UncertaintyWarning::WeakDirection {
                    direction: eig.eigenvectors.column(imin).into_owned(),
                    spread_m: spread(imin),
                    largest_spread_m: spread(imax),
                });
            }
        } else {
            let mut m = Matrix3::zeros();
            for q in fitted {
                let d = q - self.centroid;
                m += Matrix3::identity() * d.norm_squared() - d * d.transpose();
            }
            let eig = m.symmetric_eigen();
            let (imin, imax) = min_max_index(&eig.eigenvalues);
            let lever = |i: usize| (eig.eigenvalues[i].max(0.0) / n).sqrt();
            self.lever_arms_m = sorted_desc([lever(0), lever(1), lever(2)]);
            if lever(imin) < weak_ratio * lever(imax) {
                let axis: Vector3<f64> = eig.eigenvectors.column(imin).into_owned();
                let sigma_rot = (axis.transpose() * self.rotation_covariance() * axis)[(0, 0)]
                    .max(0.0)
                    .sqrt();
                self.warnings.push(UncertaintyWarning::WeakRotation {
                    axis,
                    lever_arm_m: lever(imin),
                    largest_lever_arm_m: lever(imax),
                    rotation_sigma_rad: sigma_rot,
                });
            }
        }
    }

    /// The fitting method.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The measurement sigma used, m per coordinate.
    pub fn sigma_m(&self) -> f64 {
        self.sigma_m
    }

    /// Where that sigma comes from.
    pub fn sigma_source(&self) -> SigmaSource {
        self.sigma_source
    }

    /// Residual degrees of freedom `3n - k`.
    pub fn residual_dof(&self) -> usize {
        self.dof
    }

    /// The measured region (target frame).
    pub fn region(&self) -> &MeasuredRegion {
        &self.region
    }

    /// Rotation lever arms (rigid, similarity: RMS distance of the points from each
    /// principal rotation axis) or source spreads (affine), m, largest first.
    pub fn lever_arms_m(&self) -> [f64; 3] {
        self.lever_arms_m
    }

    /// Covariance of the rotation error of every pose, rad^2 (target frame).
    pub fn rotation_covariance(&self) -> Matrix3<f64> {
        let s = &self.rotation_jacobian;
        let c = s * &self.parameter_covariance * s.transpose();
        Matrix3::from_fn(|i, j| c[(i, j)])
    }

    /// The 6x6 covariance (SI: m^2, m rad, rad^2) of the frame change as a base-frame twist
    /// `[x, y, z, rx, ry, rz]` at the target frame's origin: the first three the error of
    /// the point the correction puts at the origin, the last three the rotation error. For
    /// the base-frame correction `C = base_from_real * inverse(base_from_virtual)`, this is
    /// the covariance of `C` (the CAD frame is exact).
    pub fn covariance(&self) -> Matrix6<f64> {
        let k = self.information.nrows();
        let mut m = DMatrix::zeros(6, k);
        let b = self.position_jacobian(&Vector3::zeros());
        m.rows_mut(0, 3).copy_from(&b);
        m.rows_mut(3, 3).copy_from(&self.rotation_jacobian);
        let c = &m * &self.parameter_covariance * m.transpose();
        Matrix6::from_fn(|i, j| c[(i, j)])
    }

    /// The bound of a target at `position` (target frame).
    pub fn target(&self, position: &Vector3<f64>) -> TargetBound {
        let cov = self.position_covariance_with(position, &self.parameter_covariance);
        let outside_m = self.region.distance_outside(position);
        TargetBound {
            position_95_m: radius_bound(&cov, self.bound_dof()),
            rotation_95_rad: self.rotation_95_rad,
            extrapolated: outside_m > 0.0,
            outside_m,
            position_covariance_m2: cov,
        }
    }

    fn position_covariance_with(&self, p: &Vector3<f64>, cov: &DMatrix<f64>) -> Matrix3<f64> {
        let b = self.position_jacobian(p);
        let c = &b * cov * b.transpose();
        Matrix3::from_fn(|i, j| c[(i, j)])
    }

    /// The target whose position, added as one more measured point (with the same sigma),
    /// lowers the largest position bound over `targets` most. Candidates are at most
    /// [`MAX_SUGGESTION_CANDIDATES`] targets evenly spaced along the list, each scored by the
    /// largest RMS position error `sqrt(tr Sigma_p)` over at most
    /// [`MAX_SUGGESTION_EVALUATED`] evenly spaced targets; the chosen one's bounds are then
    /// computed in full. `None` for an empty list.
    pub fn suggest_next_point(&self, targets: &[Vector3<f64>]) -> Option<NextPoint> {
        if targets.is_empty() {
            return None;
        }
        let evenly = |limit: usize| -> Vec<usize> {
            let n = targets.len();
            if n <= limit {
                (0..n).collect()
            } else {
                (0..limit).map(|i| i * (n - 1) / (limit - 1)).collect()
            }
        };
        let candidates = evenly(MAX_SUGGESTION_CANDIDATES);
        let evaluated = evenly(MAX_SUGGESTION_EVALUATED);
        let jacobians: Vec<DMatrix<f64>> = evaluated
            .iter()
            .map(|&i| self.position_jacobian(&targets[i]))
            .collect();
        let sigma2 = self.sigma_m * self.sigma_m;
        let mut best: Option<(f64, usize, DMatrix<f64>)> = None;
        for &c in &candidates {
            let b = self.position_jacobian(&targets[c]);
            let info = &self.information + b.transpose() * &b;
            let Ok(inv) = cholesky_inverse(&info, "information matrix") else {
                continue;
            };
            let worst = jacobians
                .iter()
                .map(|b| (b * &inv * b.transpose()).trace())
                .fold(0.0, f64::max);
            if best.as_ref().is_none_or(|(w, _, _)| worst < *w) {
                best = Some((worst, c, inv * sigma2));
            }
        }
        let (_, index, cov) = best?;
        let worst = |cov: &DMatrix<f64>| {
            targets
                .iter()
                .map(|p| radius_bound(&self.position_covariance_with(p, cov), self.bound_dof()))
                .fold(0.0, f64::max)
        };
        Some(NextPoint {
            index,
            worst_before_m: worst(&self.parameter_covariance),
            worst_after_m: worst(&cov),
        })
    }
}

fn min_max_index(v: &Vector3<f64>) -> (usize, usize) {
    let mut imin = 0;
    let mut imax = 0;
    for i in 1..3 {
        if v[i] < v[imin] {
            imin = i;
        }
        if v[i] > v[imax] {
            imax = i;
        }
    }
    (imin, imax)
}

fn sorted_desc(mut v: [f64; 3]) -> [f64; 3] {
    v.sort_by(|a, b| b.total_cmp(a));
    v
}

#[cfg(test)]
mod tests;
