//! What every fit reports ([`Diagnostics`]: residuals, leave-one-out, outliers,
//! [`Conditioning`]) and the input checks every fit shares (counts, finiteness, duplicated,
//! collinear or coplanar points).

use std::fmt;

use nalgebra::{Matrix3, Point3, Vector3};

use super::{FitOptions, Method};
use crate::error::{RegistrationError, Result, finite};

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

/// Largest coordinate magnitude (metres) a fit accepts: `1e100`. Fits square coordinates
/// (covariances, cross-covariances, QR); beyond about `1e150` the squares overflow and the
/// result would be NaN, so far larger inputs are refused before fitting rather than returned
/// as a NaN transform.
pub const MAX_COORDINATE_M: f64 = 1e100;

/// Refuses a fit whose transform or residuals came out non-finite.
pub(super) fn ensure_finite(
    method: Method,
    linear: &Matrix3<f64>,
    translation: &Vector3<f64>,
    diagnostics: &Diagnostics,
) -> Result<()> {
    let finite_values = linear
        .iter()
        .chain(translation.iter())
        .all(|v| v.is_finite())
        && diagnostics.rms_m.is_finite()
        && diagnostics.max_m.is_finite();
    if finite_values {
        Ok(())
    } else {
        Err(RegistrationError::NonFiniteResult {
            what: format!("the {method} fit"),
            reason: format!(
                "the arithmetic overflowed or the points do not determine a transform (rms residual {} m)",
                diagnostics.rms_m
            ),
        })
    }
}

/// A named point list with its principal spreads.
type PointSet<'a> = (&'static str, &'a [Point3<f64>], [f64; 3]);

pub(super) struct Checked {
    pub(super) source_centroid: Vector3<f64>,
    pub(super) target_centroid: Vector3<f64>,
    pub(super) conditioning: Conditioning,
    pub(super) warnings: Vec<Warning>,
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

/// Every coordinate of both point lists finite, then every one within
/// [`MAX_COORDINATE_M`], each error naming the list, the pair and the axis.
fn check_coordinates(to_points: &[Point3<f64>], from_points: &[Point3<f64>]) -> Result<()> {
    for (name, points) in [("to_points", to_points), ("from_points", from_points)] {
        for (i, p) in points.iter().enumerate() {
            for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                finite(|| format!("{name}[{i}].{axis}"), p[k])?;
            }
        }
    }
    for (name, points) in [("to_points", to_points), ("from_points", from_points)] {
        for (i, p) in points.iter().enumerate() {
            for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                if p[k].abs() > MAX_COORDINATE_M {
                    return Err(RegistrationError::CoordinateOutOfRange {
                        field: format!("{name}[{i}].{axis}"),
                        value: p[k],
                        limit: MAX_COORDINATE_M,
                    });
                }
            }
        }
    }
    Ok(())
}

/// One point set checked for what `method` needs: no repeated point, and the spread ratio
/// `sigma2/sigma1` (rigid, similarity: not collinear) or `sigma3/sigma1` (affine: not
/// coplanar) above [`FitOptions::degenerate_ratio`]; a ratio below
/// [`FitOptions::ill_conditioned_ratio`] is the returned warning.
fn check_set(
    set: &'static str,
    points: &[Point3<f64>],
    spread: [f64; 3],
    method: Method,
    options: &FitOptions,
) -> Result<Option<Warning>> {
    let (which, k) = if method == Method::Affine {
        ("sigma3/sigma1", 2)
    } else {
        ("sigma2/sigma1", 1)
    };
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
    Ok(
        (ratio < options.ill_conditioned_ratio).then_some(Warning::IllConditioned {
            set,
            ratio,
            which,
        }),
    )
}

pub(super) fn validate(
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
    check_coordinates(to_points, from_points)?;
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
    let k = if method == Method::Affine { 2 } else { 1 };
    let sets: &[PointSet<'_>] = if method == Method::Affine {
        &[("source", from_points, source_spread_m)]
    } else {
        &[
            ("source", from_points, source_spread_m),
            ("target", to_points, target_spread_m),
        ]
    };
    for &(set, points, spread) in sets {
        if let Some(warning) = check_set(set, points, spread, method, options)? {
            warnings.push(warning);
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

pub(super) fn diagnostics(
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
