//! Choosing `W0` and `mu0` (beyond the thesis: its section 5.2 asks for "a proper method to
//! determine mu0 and W0").
//!
//! The procedure:
//!
//! 1. **`W0` from the workspace.** Draw `samples` joint vectors uniformly within the limits
//!    (seeded, so the result is reproducible), compute `W` at each, and take the
//!    `percentile`-quantile (default the 5 % quantile): damping then engages only in the
//!    least manipulable 5 % of the robot's configuration space.
//! 2. **`mu0` from the joint step.** On a probe path, follow it with eq 3.17 damping for each
//!    candidate `mu0` (a logarithmic grid) and take the *smallest* `mu0` whose largest joint step
//!    between samples stays within `max_joint_step_rad`: the least damping (hence the least
//!    deviation) that still keeps the motion smooth. The probe is the user's path when given;
//!    otherwise a 50 mm linear move into the least manipulable of the workspace samples and
//!    back out, along the task direction that configuration cannot move in (the left singular
//!    vector of its smallest singular value), from the side the robot can reach: the hardest
//!    case for the damping.
//!
//! The trade-off table (per `mu0`: largest joint step, largest deviation, feasibility) is
//! returned so that a user can pick another point on it.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robocal_ik::Tracker;
use robocal_kinematics::{Robot, jacobian_svd};

use crate::branch::{FAR_MAX_JOINT_STEP, ik_config};
use crate::check::follow_path;
use crate::error::{PathError, Result};
use crate::params::Params;
use crate::path::{Path, Waypoint};

/// Settings of [`tune`].
#[derive(Debug, Clone, PartialEq)]
pub struct TuneConfig {
    /// Workspace samples for the `W` distribution. Default 5000.
    pub samples: usize,
    /// Quantile of `W` taken as `W0`, in `(0, 1)`. Default 0.05.
    pub percentile: f64,
    /// `mu0` candidates, ascending. Default `0.005 * 1.5^k` up to 1.
    pub mu0_candidates: Vec<f64>,
    /// RNG seed of the workspace sampling.
    pub rng_seed: u64,
}

impl Default for TuneConfig {
    fn default() -> Self {
        let mut c = Vec::new();
        let mut mu = 0.005;
        while mu <= 1.0 {
            c.push(mu);
            mu *= 1.5;
        }
        TuneConfig {
            samples: 5000,
            percentile: 0.05,
            mu0_candidates: c,
            rng_seed: 0x7e57_3a1d,
        }
    }
}

/// One row of the `mu0` trade-off.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TradeoffRow {
    /// The candidate.
    pub mu0: f64,
    /// Largest joint step between consecutive samples, rad.
    pub max_joint_step_rad: f64,
    /// Largest position deviation, m.
    pub max_position_deviation_m: f64,
    /// Largest rotation deviation, rad.
    pub max_rotation_deviation_rad: f64,
    /// The probe path is feasible with it.
    pub feasible: bool,
}

/// The result of [`tune`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TuneResult {
    /// The chosen `W0`.
    pub w0: f64,
    /// Quantiles of `W` over the workspace: `(quantile, W)` for 1, 5, 10, 25, 50, 75, 90 %.
    pub w_quantiles: Vec<(f64, f64)>,
    /// The chosen `mu0`.
    pub mu0: f64,
    /// Whether some candidate kept the joint step within the limit (else `mu0` is the candidate
    /// with the smallest joint step).
    pub mu0_meets_joint_step: bool,
    /// Per candidate `mu0`.
    pub tradeoff: Vec<TradeoffRow>,
    /// What the probe path was.
    pub probe: String,
}

/// `W` at `samples` uniformly drawn configurations, sorted ascending, and the configuration
/// with the smallest `W`.
fn workspace_w(robot: &Robot, samples: usize, seed: u64) -> Result<(Vec<f64>, Vec<f64>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (lo, hi): (Vec<f64>, Vec<f64>) = robot.joints().iter().map(|j| j.sampling_range()).unzip();
    let mut q = vec![0.0; robot.n_joints()];
    let mut ws = Vec::with_capacity(samples);
    let mut worst = (f64::INFINITY, q.clone());
    for _ in 0..samples {
        for k in 0..q.len() {
            q[k] = rng.random_range(lo[k]..=hi[k]);
        }
        let w = robot.yoshikawa(&q)?;
        if w < worst.0 {
            worst = (w, q.clone());
        }
        ws.push(w);
    }
    ws.sort_by(f64::total_cmp);
    Ok((ws, worst.1))
}

fn quantile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let idx = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[idx.min(sorted.len() - 1)]
}

/// The probe path of step 2 (see the module docs) and its start joints.
fn probe_path(robot: &Robot, q_singular: &[f64], params: &Params) -> Result<(Path, Vec<f64>)> {
    let j = robot.jacobian(q_singular)?;
    let svd = jacobian_svd(&j);
    let k = svd.count.saturating_sub(1);
    let u = svd.u.column(k);
    let center = robot.fk(q_singular)?;
    let mut dir = Vector3::new(u[0], u[1], u[2]);
    let mut rot = Vector3::new(u[3], u[4], u[5]);
    // Scale the 6-vector so that its larger part spans the probe: 50 mm or 10 deg each way.
    let scale = if dir.norm() > 1e-3 {
        0.05 / dir.norm()
    } else {
        0.1745 / rot.norm().max(1e-12)
    };
    dir *= scale;
    rot *= scale;
    let at = |t: f64| {
        Isometry3::from_parts(
            Translation3::from(center.translation.vector + dir * t),
            UnitQuaternion::from_scaled_axis(rot * t) * center.rotation,
        )
    };
    // Near the workspace boundary the lost direction points out of reach on one side: start
    // on the side the robot reaches, go into the singular pose and back out.
    let rule = params.step_rule();
    let far = ik_config(params, params.max_iterations_far, FAR_MAX_JOINT_STEP);
    let mut tracker = Tracker::new(robot.clone(), &rule, far, q_singular)?;
    let mut best: Option<(f64, Isometry3<f64>, Vec<f64>)> = None;
    for side in [-1.0, 1.0] {
        let pose = at(side);
        tracker.set_joints(q_singular)?;
        let sol = *tracker.reach(&pose, &far)?;
        if best.as_ref().is_none_or(|b| sol.position_error_m < b.0) {
            best = Some((sol.position_error_m, pose, tracker.joints().to_vec()));
        }
    }
    let (_, start_pose, start) = best.ok_or_else(|| PathError::InvalidParameter {
        name: "probe",
        reason: "no probe start".into(),
    })?;
    Ok((
        Path::new(vec![
            Waypoint::linear(start_pose),
            Waypoint::linear(center),
            Waypoint::linear(start_pose),
        ]),
        start,
    ))
}

/// Chooses `W0` and `mu0` (see the module docs). `probe` is the user's path and start joints;
/// `None` builds the singular probe. `params` gives the tolerances and the joint-step limit.
///
/// # Errors
/// [`PathError::InvalidParameter`] for a bad configuration; errors of the probe's follow.
///
/// # Example
/// ```
/// use robocal_kinematics::builtin;
/// use robocal_pathregen::{Params, TuneConfig, tune};
/// let robot = builtin("indy7")?;
/// let config = TuneConfig { samples: 300, ..TuneConfig::default() };
/// let result = tune(&robot, None, &Params::default(), &config)?;
/// assert!(result.w0 > 0.0 && result.mu0 > 0.0);
/// assert_eq!(result.tradeoff.len(), config.mu0_candidates.len());
/// # Ok::<(), robocal_pathregen::PathError>(())
/// ```
pub fn tune(
    robot: &Robot,
    probe: Option<(&Path, &[f64])>,
    params: &Params,
    config: &TuneConfig,
) -> Result<TuneResult> {
    check_config(config)?;
    let (ws, worst) = workspace_w(robot, config.samples, config.rng_seed)?;
    let w0 = quantile(&ws, config.percentile);
    if w0.is_nan() || w0 <= 0.0 {
        return Err(PathError::InvalidParameter {
            name: "percentile",
            reason: format!(
                "the {} quantile of W is {w0}; choose a larger one",
                config.percentile
            ),
        });
    }
    let w_quantiles = [0.01, 0.05, 0.1, 0.25, 0.5, 0.75, 0.9]
        .iter()
        .map(|&p| (p, quantile(&ws, p)))
        .collect();
    let (probe_path, probe_start, probe_name) = match probe {
        Some((p, q)) => (p.clone(), q.to_vec(), "the given path".to_string()),
        None => {
            let (p, q) = probe_path(robot, &worst, params)?;
            (
                p,
                q,
                format!(
                    "linear move through the least manipulable of {} workspace samples (W = {:.2e}), along its lost direction",
                    config.samples, ws[0]
                ),
            )
        }
    };
    let tradeoff = tradeoff_rows(robot, (&probe_path, &probe_start), params, w0, config)?;
    let (mu0, ok) = choose_mu0(&tradeoff, params, config);
    Ok(TuneResult {
        w0,
        w_quantiles,
        mu0,
        mu0_meets_joint_step: ok,
        tradeoff,
        probe: probe_name,
    })
}

/// Checks a tuning configuration: at least 10 samples, a percentile in `(0, 1)`, at least
/// one candidate `mu0`, all positive.
fn check_config(config: &TuneConfig) -> Result<()> {
    if config.samples < 10 {
        return Err(PathError::InvalidParameter {
            name: "samples",
            reason: format!("need at least 10 workspace samples, got {}", config.samples),
        });
    }
    if !(config.percentile > 0.0 && config.percentile < 1.0) {
        return Err(PathError::InvalidParameter {
            name: "percentile",
            reason: format!("must lie in (0, 1), got {}", config.percentile),
        });
    }
    if config.mu0_candidates.is_empty()
        || config
            .mu0_candidates
            .iter()
            .any(|m| m.is_nan() || *m <= 0.0)
    {
        return Err(PathError::InvalidParameter {
            name: "mu0_candidates",
            reason: "need at least one positive candidate".into(),
        });
    }
    Ok(())
}

/// The probe path followed once per candidate `mu0` with `W0 = w0`: the largest joint step,
/// the deviations and the verdict of each.
fn tradeoff_rows(
    robot: &Robot,
    (probe_path, probe_start): (&Path, &[f64]),
    params: &Params,
    w0: f64,
    config: &TuneConfig,
) -> Result<Vec<TradeoffRow>> {
    let mut tradeoff = Vec::new();
    for &mu0 in &config.mu0_candidates {
        let p = Params {
            w0,
            mu0,
            ..params.clone()
        };
        let regen = follow_path(robot, probe_path, probe_start, &p)?;
        let v = regen.verdict();
        tradeoff.push(TradeoffRow {
            mu0,
            max_joint_step_rad: v.max_joint_step_rad,
            max_position_deviation_m: v.max_position_deviation_m,
            max_rotation_deviation_rad: v.max_rotation_deviation_rad,
            feasible: v.feasible,
        });
    }
    Ok(tradeoff)
}

/// The first (least damping) candidate whose largest joint step meets
/// [`Params::max_joint_step_rad`], and `true`; when none does, the one with the smallest
/// joint step (the first of equals), and `false`.
fn choose_mu0(tradeoff: &[TradeoffRow], params: &Params, config: &TuneConfig) -> (f64, bool) {
    let meets = tradeoff
        .iter()
        .find(|r| r.max_joint_step_rad <= params.max_joint_step_rad);
    match meets {
        Some(r) => (r.mu0, true),
        None => (
            tradeoff
                .iter()
                .min_by(|a, b| a.max_joint_step_rad.total_cmp(&b.max_joint_step_rad))
                .map_or(config.mu0_candidates[0], |r| r.mu0),
            false,
        ),
    }
}
