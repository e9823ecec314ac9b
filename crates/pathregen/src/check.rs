//! Following a path with closed-loop IK: the per-sample record and the regenerated path.
//!
//! Each sample is one warm-started solve of `robocal_ik`'s [`Tracker`] (thesis Algorithm 1,
//! eq 3.18):
//!
//! `q <- q + J*(q) K e(q)`, repeated until `|e_p| <= epsilon_p` and `|e_r| <= epsilon_r` or
//! `M` iterations, where `J*` is the step rule [`Params::rule`] (by default weighted DLS with eq 3.17 damping)
//! and `e = [p_t - p; log(R_t R^T)]`. Joints are clamped into their limits after each step.
//! This crate runs no IK loop of its own: the tracker owns it, and a `Recorder` turns the
//! tracker's state into one [`Sample`] per sample.
//!
//! The IK allocates nothing per sample (the tracker owns its buffers and its FK and Jacobian
//! of one sample are the first iteration of the next); the record grows as the path is
//! followed, after the whole path's sample count was checked against
//! [`MAX_SAMPLES_PER_PATH`]. Per sample it costs one FK-plus-Jacobian evaluation
//! and one step per iteration, and one `J J^T` Cholesky factorisation for the record: `W` is
//! the product of the factor's diagonal (`sqrt(det(J J^T)) = prod diag(L)`), and `sigma_min`
//! is estimated by inverse iteration on the same factor, warm-started from the previous
//! sample's eigenvector (three solves; the Rayleigh quotient is an upper bound of
//! `sigma_min^2`, and is exact in the limit). [`Params::exact_min_singular_value`] switches to
//! a full eigen-decomposition.

use nalgebra::{
    Isometry3, IsometryMatrix3, Matrix6xX, SymmetricEigen, UnitQuaternion, Vector3, Vector6,
};
use robocal_ik::{
    ErrorMeasure, IkConfig, IterativeSolver, LevenbergMarquardt, StepRule, TrackResult, Tracker,
};
use robocal_kinematics::sym6::{Cholesky6, JjtFactor, sym6_to_matrix};
use robocal_kinematics::{Robot, jacobian_svd, yoshikawa};

use crate::branch::{FAR_MAX_JOINT_STEP, branch_solver, ik_config};
use crate::error::{PathError, Result};
use crate::params::{MAX_SAMPLES_PER_PATH, Params, with_step_rule};
use crate::path::{MoveType, Path};
use crate::sampling::LinearMove;

/// The record of one path sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// The segment the sample belongs to: `j` for the move into waypoint `j`, 0 for the start.
    pub segment: usize,
    /// `Some(j)` when this sample is waypoint `j`.
    pub waypoint: Option<usize>,
    /// Arc length of the desired path from its start to this sample, m.
    pub path_length_m: f64,
    /// The pose the path asks for.
    pub desired: Isometry3<f64>,
    /// The pose the regenerated joints reach (FK of [`Regeneration::joints`]).
    pub achieved: Isometry3<f64>,
    /// `|p_desired - p_achieved|`, m.
    pub position_deviation_m: f64,
    /// Rotation angle between desired and achieved orientation, rad.
    pub rotation_deviation_rad: f64,
    /// Yoshikawa manipulability `W` at the achieved joints.
    pub manipulability: f64,
    /// Smallest singular value of the Jacobian at the achieved joints (see the module docs).
    pub min_singular_value: f64,
    /// Largest damping factor `mu` used by the step rule in this sample's iterations.
    pub damping: f64,
    /// IK iterations taken (0 when the warm start already was within tolerance, and for the
    /// interpolated samples of a joint move).
    pub iterations: u32,
    /// Whether the sample ended within the tolerances.
    pub converged: bool,
    /// Whether a joint was clamped at a limit during this sample's iterations.
    pub clamped: bool,
    /// Smallest distance of any joint to its nearer limit, rad (m for prismatic joints).
    pub distance_to_limits: f64,
    /// Largest joint change from the previous sample, rad.
    pub joint_step_rad: f64,
    /// Whether the sample is an interpolated point of a joint move (no Cartesian target).
    pub joint_move: bool,
    /// For a waypoint that was not reached: `Some(false)` when a global search (random
    /// restarts) found no IK solution of its pose at all, `Some(true)` when it found one;
    /// `None` when not tested.
    pub reachable: Option<bool>,
}

/// The result of following a path: every sample's record and joints.
#[derive(Debug, Clone)]
pub struct Regeneration {
    /// Number of joints (the stride of [`Regeneration::joints`]).
    pub n_joints: usize,
    /// One record per sample, in path order.
    pub samples: Vec<Sample>,
    /// Joint values of all samples, flat: sample `k` is `joints[k * n_joints..(k + 1) * n_joints]`.
    pub joints: Vec<f64>,
    /// For every waypoint, the index of its sample.
    pub waypoint_samples: Vec<usize>,
    /// The joints the check started from (before solving onto waypoint 0).
    pub start_joints: Vec<f64>,
    /// The desired path.
    pub path: Path,
    /// The parameters used.
    pub params: Params,
    /// Name of the step rule used.
    pub rule: String,
    /// Per joint, whether it is revolute (the wrist-flip check looks at revolute joints).
    pub revolute: Vec<bool>,
    /// Per joint, the model's velocity limit, rad/s (m/s for a prismatic joint), when it
    /// states one (the joint-speed check).
    pub velocity_limits: Vec<Option<f64>>,
}

impl Regeneration {
    /// The joints of sample `k`.
    ///
    /// # Panics
    /// When `k` is not a sample index (an internal indexing error, not user input).
    pub fn sample_joints(&self, k: usize) -> &[f64] {
        &self.joints[k * self.n_joints..(k + 1) * self.n_joints]
    }

    /// The regenerated waypoint poses (achieved poses at the waypoints).
    pub fn regenerated_path(&self) -> Path {
        let mut path = self.path.clone();
        for (w, &k) in path.waypoints.iter_mut().zip(&self.waypoint_samples) {
            w.pose = self.samples[k].achieved;
        }
        path
    }

    /// The smallest manipulability over all samples.
    pub fn min_manipulability(&self) -> f64 {
        self.samples
            .iter()
            .map(|s| s.manipulability)
            .fold(f64::INFINITY, f64::min)
    }
}

/// Where the check starts.
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    /// From these joints (SI); the first waypoint is solved from them, so they pick the branch.
    Joints(Vec<f64>),
    /// Solve the first waypoint globally and try every distinct branch (see
    /// [`crate::regenerate_best_branch`]).
    Global,
}

/// The result of one IK solve, as recorded in a [`Sample`].
#[derive(Debug, Clone, Copy)]
struct Outcome {
    iterations: u32,
    damping: f64,
    converged: bool,
    clamped: bool,
    position_error: f64,
    rotation_error: f64,
    reachable: Option<bool>,
}

impl Outcome {
    fn of(r: &TrackResult) -> Self {
        Outcome {
            iterations: r.iterations.min(u32::MAX as usize) as u32,
            damping: r.max_damping,
            converged: r.converged,
            clamped: r.clamped,
            position_error: r.position_error_m,
            rotation_error: r.rotation_error_rad,
            reachable: None,
        }
    }

    /// An interpolated point of a joint move: on its own pose by construction.
    const INTERPOLATED: Outcome = Outcome {
        iterations: 0,
        damping: 0.0,
        converged: true,
        clamped: false,
        position_error: 0.0,
        rotation_error: 0.0,
        reachable: None,
    };
}

fn to_public(iso: &IsometryMatrix3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        iso.translation,
        UnitQuaternion::from_rotation_matrix(&iso.rotation),
    )
}

/// The path follower: `robocal_ik`'s warm-started [`Tracker`] for the samples and far solves,
/// the branch enumeration for unreachable waypoints, and the per-sample measures.
struct Follower<'a, R: StepRule + ?Sized> {
    tracker: Tracker<&'a R>,
    params: &'a Params,
    /// Iteration parameters of a far solve (start waypoint, end of a joint move).
    far: IkConfig,
    /// The branch enumeration, built on the first waypoint that is not reached.
    branches: Option<IterativeSolver<LevenbergMarquardt>>,
    /// The geometric Jacobian when the rule steps with the RPY one.
    geometric: Matrix6xX<f64>,
    /// Warm start of the inverse iteration for `sigma_min`.
    eigvec: Vector6<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// The joints of the last sample that reached its pose: the re-seed after an unreachable
    /// stretch.
    last_good: Vec<f64>,
    /// Samples in a row beyond the allowed deviation.
    lost: usize,
    /// Whether a pose of the current lost stretch was found unreachable (no IK solution).
    in_unreachable: bool,
    /// `Robot::reach_bound_m` with a margin: no TCP position lies farther from the base origin.
    reach_bound_m: f64,
    /// The inverse of the robot's base transform (world to base).
    base_from_world: Isometry3<f64>,
}

/// The largest magnitude a commanded joint value may have (rad or m), whatever the limits: a
/// value beyond it is not a position a controller can mean (`1e300 rad`), and is treated as
/// outside the limits.
pub const MAX_COMMANDED_JOINT: f64 = 1e4;

/// The commanded joints `q` (robot model convention, SI) as the follower reaches them, and
/// whether they are all allowed: a value that is not finite or beyond
/// [`MAX_COMMANDED_JOINT`] is replaced by `fallback` (the joint stays where it is), one outside
/// its limits is clamped into them.
///
/// # Errors
/// [`PathError::JointCount`] when `q` or `fallback` has not one value per joint.
pub fn commanded_joints(robot: &Robot, q: &[f64], fallback: &[f64]) -> Result<(Vec<f64>, bool)> {
    let n = robot.n_joints();
    for (what, v) in [("commanded joints", q), ("joints", fallback)] {
        if v.len() != n {
            return Err(PathError::JointCount {
                what: what.into(),
                expected: n,
                got: v.len(),
            });
        }
    }
    let mut ok = true;
    let out = q
        .iter()
        .zip(fallback)
        .zip(robot.joints())
        .map(|((&v, &here), joint)| {
            let (lo, hi) = (joint.limits.lower, joint.limits.upper);
            if !v.is_finite() || v.abs() > MAX_COMMANDED_JOINT {
                ok = false;
                here.max(lo).min(hi)
            } else if !joint.limits.contains(v) {
                ok = false;
                v.max(lo).min(hi)
            } else {
                v
            }
        })
        .collect();
    Ok((out, ok))
}

/// In a stretch of samples beyond the allowed deviation, every this many samples (and at each
/// waypoint) the pose is tested for an IK solution near the last good joints.
const REACH_TEST_EVERY: usize = 16;

impl<'a, R: StepRule + ?Sized> Follower<'a, R> {
    fn new(robot: &Robot, rule: &'a R, params: &'a Params, q0: &[f64]) -> Result<Self> {
        let n = robot.n_joints();
        let config = ik_config(params, params.max_iterations, f64::INFINITY);
        Ok(Follower {
            tracker: Tracker::new(robot.clone(), rule, config, q0)?,
            params,
            far: ik_config(params, params.max_iterations_far, FAR_MAX_JOINT_STEP),
            branches: None,
            geometric: Matrix6xX::zeros(n),
            eigvec: Vector6::repeat(1.0 / 6f64.sqrt()),
            lower: robot.limits().map(|l| l.lower).collect(),
            upper: robot.limits().map(|l| l.upper).collect(),
            last_good: q0.to_vec(),
            lost: 0,
            in_unreachable: false,
            reach_bound_m: robot.reach_bound_m() * (1.0 + 1e-9) + 1e-9,
            base_from_world: robot.base().inverse(),
        })
    }

    fn q(&self) -> &[f64] {
        self.tracker.joints()
    }

    /// Whether `target`'s position lies beyond the reach bound (computed once, in
    /// `Follower::new`) by more than `margin_m`: no joint values come within `margin_m` of it,
    /// so no IK is run.
    fn beyond_reach(&self, target: &Isometry3<f64>, margin_m: f64) -> bool {
        let p = self.base_from_world * nalgebra::Point3::from(target.translation.vector);
        p.coords.norm() > self.reach_bound_m + margin_m
    }

    /// The IK solution of `target` nearest to `reference` among its distinct branches; none,
    /// without a search, for a target beyond the robot's reach ([`beyond_reach`]).
    fn nearest(&mut self, target: &Isometry3<f64>, reference: &[f64]) -> Result<Option<Vec<f64>>> {
        if self.beyond_reach(target, 0.0) {
            return Ok(None);
        }
        if self.branches.is_none() {
            self.branches = Some(branch_solver(self.tracker.robot(), self.params)?);
        }
        match self.branches.as_mut() {
            Some(b) => Ok(b.nearest_solution(target, reference, 64, 0x5eed)?),
            None => Ok(None),
        }
    }

    /// `(W, sigma_min)` at the current joints, of the geometric Jacobian. With the geometric
    /// error the tracker's own `J J^T` factor is used, which its next step reuses.
    fn measure(&mut self) -> Result<(f64, f64)> {
        let exact = self.params.exact_min_singular_value;
        if self.params.error_measure != ErrorMeasure::Geometric {
            // The step used the analytic Jacobian: measure on the geometric one.
            self.tracker
                .robot()
                .fk_jacobian_into(self.tracker.joints(), &mut self.geometric)?;
            if self.geometric.ncols() < 6 {
                return Ok(measure_short(&self.geometric));
            }
            let pre = JjtFactor::of(&self.geometric);
            return Ok(measure_of(&pre, &mut self.eigvec, exact));
        }
        if self.tracker.jacobian().ncols() < 6 {
            return Ok(measure_short(self.tracker.jacobian()));
        }
        let pre = self.tracker.jjt_factor();
        Ok(measure_of(pre, &mut self.eigvec, exact))
    }

    fn distance_to_limits(&self) -> f64 {
        self.q()
            .iter()
            .zip(self.lower.iter().zip(&self.upper))
            .map(|(v, (lo, hi))| (v - lo).min(hi - v))
            .fold(f64::INFINITY, f64::min)
    }

    /// Puts the arm on the commanded joints `q` of a waypoint whose pose is `target` (see
    /// [`commanded_joints`]); a joint outside its limits (clamped) makes the outcome not
    /// converged and clamped (`joint-limit`).
    fn commanded(&mut self, q: &[f64], target: &Isometry3<f64>) -> Result<Outcome> {
        let (q, allowed) = commanded_joints(self.tracker.robot(), q, self.q())?;
        self.tracker.set_joints(&q)?;
        let mut outcome = Outcome::of(self.tracker.measure(target)?);
        outcome.iterations = 0;
        outcome.damping = 0.0;
        if !allowed {
            outcome.converged = false;
            outcome.clamped = true;
        }
        Ok(outcome)
    }

    /// Solves `target` from the current joints with a far solve (the path's rule, joint-step
    /// cap, `max_iterations_far`); when that fails and `fallback_near` is given, takes the
    /// distinct IK solution nearest to it (the configuration a controller's joint move would
    /// choose).
    fn far_solve(
        &mut self,
        target: &Isometry3<f64>,
        fallback_near: Option<&[f64]>,
    ) -> Result<Outcome> {
        let seed = self.q().to_vec();
        if self.beyond_reach(target, 0.0) {
            // No configuration reaches it: no solve, no search.
            let mut outcome = Outcome::of(self.tracker.measure(target)?);
            outcome.reachable = Some(false);
            outcome.clamped = !outcome.converged && self.distance_to_limits() <= 0.0;
            return Ok(outcome);
        }
        let far = self.far;
        let reached = *self.tracker.reach(target, &far)?;
        let mut reachable = None;
        if !reached.converged {
            let near = self.nearest(target, fallback_near.unwrap_or(&seed))?;
            reachable = Some(near.is_some());
            if let (Some(near), Some(_)) = (near, fallback_near) {
                self.tracker.set_joints(&near)?;
            }
        }
        let mut outcome = Outcome::of(self.tracker.measure(target)?);
        outcome.reachable = reachable;
        outcome.iterations = reached.iterations.min(u32::MAX as usize) as u32;
        outcome.damping = reached.max_damping;
        outcome.clamped = !outcome.converged && self.distance_to_limits() <= 0.0;
        Ok(outcome)
    }
}

/// Whether `target`'s position lies farther from the robot's base than any configuration can
/// put the TCP (`Robot::reach_bound_m`, the chain's fixed lengths, tool and prismatic travel
/// added up): the cheap test that keeps a path in the wrong units (metres read as
/// millimetres the other way round, a waypoint 50 m away) from an IK search per sample.
pub(crate) fn beyond_reach(robot: &Robot, target: &Isometry3<f64>) -> bool {
    let reach = robot.reach_bound_m();
    let d = (target.translation.vector - robot.base().translation.vector).norm();
    reach.is_finite() && d > reach * (1.0 + 1e-9) + 1e-9
}

/// `(W, sigma_min)` of a chain with fewer than six joints: the product of the singular values
/// and the smallest one, from the SVD.
fn measure_short(j: &Matrix6xX<f64>) -> (f64, f64) {
    let svd = jacobian_svd(j);
    let count = svd.count;
    (
        yoshikawa(j),
        if count > 0 {
            svd.singular_values[count - 1]
        } else {
            0.0
        },
    )
}

/// `(W, sigma_min)` from `J J^T` and its factor (see the module docs); `eigvec` is the inverse
/// iteration's warm start, updated.
fn measure_of(pre: &JjtFactor, eigvec: &mut Vector6<f64>, exact: bool) -> (f64, f64) {
    let a = &pre.jjt;
    let Some(chol) = pre.factor.as_ref() else {
        return (0.0, 0.0);
    };
    let w = chol.sqrt_det();
    if exact {
        let eig = SymmetricEigen::new(sym6_to_matrix(a));
        return (w, eig.eigenvalues.min().max(0.0).sqrt());
    }
    // Three solves in a row: with L^-1 each is two matrix-vector products whose rows do not
    // wait for each other.
    let m = chol.inverse_l();
    let mut x: [f64; 6] = (*eigvec).into();
    let mut lambda = f64::INFINITY;
    for _ in 0..3 {
        let y = Cholesky6::solve_with_inverse(&m, &x);
        let yy: f64 = y.iter().map(|v| v * v).sum();
        if !(yy.is_finite() && yy > 0.0) {
            break;
        }
        lambda = x.iter().zip(&y).map(|(a, b)| a * b).sum::<f64>() / yy;
        let inv = 1.0 / yy.sqrt();
        x = y.map(|v| v * inv);
    }
    if x.iter().all(|v| v.is_finite()) {
        *eigvec = Vector6::from(x);
    }
    (w, lambda.max(0.0).sqrt())
}

fn check_start(robot: &Robot, q: &[f64]) -> Result<()> {
    if q.len() != robot.n_joints() {
        return Err(PathError::JointCount {
            what: "start joints".into(),
            expected: robot.n_joints(),
            got: q.len(),
        });
    }
    for (i, (v, joint)) in q.iter().zip(robot.joints()).enumerate() {
        if !v.is_finite() {
            return Err(PathError::NonFinite {
                source_name: "start joints".into(),
                line: 0,
                column: i + 1,
                field: format!("q{}", i + 1),
            });
        }
        if !joint.limits.contains(*v) {
            return Err(PathError::StartOutsideLimits {
                joint_idx: i,
                joint: joint.name.clone(),
                kind: joint.kind,
                value: *v,
                lower: joint.limits.lower,
                upper: joint.limits.upper,
            });
        }
    }
    Ok(())
}

/// The sample count of the whole path before any sampling: exact for linear moves, one per
/// joint move (its interpolation depends on the joints it ends at, and is checked against the
/// limit when known).
///
/// # Errors
/// [`PathError::TooManySamples`] naming the first segment at which the path exceeds
/// [`MAX_SAMPLES_PER_PATH`].
fn count_samples(path: &Path, params: &Params) -> Result<usize> {
    let mut total = 1.0_f64;
    for (j, w) in path.waypoints.windows(2).enumerate() {
        let segment = j + 1;
        let n = match w[1].move_type {
            MoveType::Linear => LinearMove::sample_count(
                &w[0].pose,
                &w[1].pose,
                params.step_length_m,
                params.step_angle_rad,
            ),
            MoveType::Joint => 1.0,
        };
        total += n;
        if total.is_nan() || total > MAX_SAMPLES_PER_PATH as f64 {
            return Err(too_many(path, segment, n));
        }
    }
    Ok(total as usize)
}

fn too_many(path: &Path, segment: usize, samples: f64) -> PathError {
    let a = path.waypoints[segment - 1].pose.translation.vector;
    let b = path.waypoints[segment].pose.translation.vector;
    PathError::TooManySamples {
        segment,
        length_mm: (b - a).norm() * 1e3,
        samples,
        limit: MAX_SAMPLES_PER_PATH,
    }
}

/// The growing record of a path: one [`Sample`] and one joint vector per sample.
struct Recorder {
    samples: Vec<Sample>,
    joints: Vec<f64>,
    waypoint_samples: Vec<usize>,
    prev_q: Vec<f64>,
    prev_desired: Vector3<f64>,
    path_length_m: f64,
}

impl Recorder {
    /// At most this many samples are reserved up front; the record grows as the path is
    /// followed, so memory follows the work actually done.
    const INITIAL_CAPACITY: usize = 1 << 14;

    fn new(path: &Path, start: &[f64], expected: usize) -> Self {
        let cap = expected.min(Self::INITIAL_CAPACITY);
        Recorder {
            samples: Vec::with_capacity(cap),
            joints: Vec::with_capacity(cap * start.len()),
            waypoint_samples: Vec::with_capacity(path.len().min(Self::INITIAL_CAPACITY)),
            prev_q: start.to_vec(),
            prev_desired: path.waypoints[0].pose.translation.vector,
            path_length_m: 0.0,
        }
    }

    /// Records the follower's current state as the sample of `desired`.
    fn record<R: StepRule + ?Sized>(
        &mut self,
        f: &mut Follower<'_, R>,
        segment: usize,
        waypoint: Option<usize>,
        desired: &Isometry3<f64>,
        outcome: &Outcome,
        joint_move: bool,
    ) -> Result<()> {
        let (w, sigma) = f.measure()?;
        self.path_length_m += (desired.translation.vector - self.prev_desired).norm();
        self.prev_desired = desired.translation.vector;
        let q = f.tracker.joints();
        let step = q
            .iter()
            .zip(&self.prev_q)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        self.prev_q.copy_from_slice(q);
        self.joints.extend_from_slice(q);
        self.samples.push(Sample {
            segment,
            waypoint,
            path_length_m: self.path_length_m,
            desired: *desired,
            achieved: to_public(f.tracker.tcp()),
            position_deviation_m: outcome.position_error,
            rotation_deviation_rad: outcome.rotation_error,
            manipulability: w,
            min_singular_value: sigma,
            damping: outcome.damping,
            iterations: outcome.iterations,
            converged: outcome.converged,
            clamped: outcome.clamped,
            distance_to_limits: f.distance_to_limits(),
            joint_step_rad: step,
            joint_move,
            reachable: outcome.reachable,
        });
        Ok(())
    }

    fn end_waypoint(&mut self) {
        self.waypoint_samples.push(self.samples.len() - 1);
    }
}

/// Follows `path` from the joints `start` with the parameters' step rule ([`Params::rule`]; by
/// default weighted DLS with eq 3.17 damping from `params.w0` and `params.mu0`).
///
/// # Errors
/// Bad input: an empty path, start joints of the wrong length, non-finite or outside the
/// limits, invalid parameters, a path of more than [`MAX_SAMPLES_PER_PATH`] samples. An
/// infeasible path is *not* an error: see the verdict.
///
/// # Example
/// ```
/// use robocal_kinematics::builtin;
/// use robocal_pathregen::{Params, Path, Waypoint, follow_path};
/// let robot = builtin("indy7")?;
/// let q0 = [0.1, -0.3, -1.2, 0.2, -1.1, 0.3];
/// let a = robot.fk(&q0)?;
/// let mut b = a;
/// b.translation.vector.z -= 0.05;
/// let path = Path::new(vec![Waypoint::linear(a), Waypoint::linear(b)]);
/// let regen = follow_path(&robot, &path, &q0, &Params::default())?;
/// assert_eq!(regen.samples.len(), 51);
/// assert!(regen.verdict().feasible);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn follow_path(
    robot: &Robot,
    path: &Path,
    start: &[f64],
    params: &Params,
) -> Result<Regeneration> {
    follow_path_with(robot, path, start, params, &mut |_, _| {})
}

/// Follows `path` from `start` with the step rule of `params` ([`Params::rule`], built by
/// [`Params::step_rule`]), calling `progress(samples_done, samples_estimated)` after every
/// segment.
///
/// # Errors
/// As [`follow_path`], and the step rule's own check (e.g. Newton-Raphson on 7 joints).
pub fn follow_path_with(
    robot: &Robot,
    path: &Path,
    start: &[f64],
    params: &Params,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Regeneration> {
    Ok(follow(robot, path, start, params, progress, false)?.0)
}

/// [`follow_path_with`], optionally stopping at the end of the first segment (or the start
/// waypoint) that has a sample with a reason ([`crate::verdict::sample_has_reason`]): then
/// the regeneration holds the samples up to there and the waypoint it stopped at is returned.
/// A path followed to its end without such a sample is feasible. The rule is built here, once
/// per path, and the follower is compiled for the concrete default rule.
pub(crate) fn follow(
    robot: &Robot,
    path: &Path,
    start: &[f64],
    params: &Params,
    progress: &mut dyn FnMut(usize, usize),
    stop_at_infeasible: bool,
) -> Result<(Regeneration, Option<usize>)> {
    params.validate()?;
    with_step_rule!(params, |rule| follow_rule(
        robot,
        path,
        start,
        params,
        rule,
        progress,
        stop_at_infeasible
    ))
}

/// [`follow`] with the rule `rule` (built from `params`).
fn follow_rule<R: StepRule + ?Sized>(
    robot: &Robot,
    path: &Path,
    start: &[f64],
    params: &Params,
    rule: &R,
    progress: &mut dyn FnMut(usize, usize),
    stop_at_infeasible: bool,
) -> Result<(Regeneration, Option<usize>)> {
    if path.is_empty() {
        return Err(PathError::EmptyPath {
            source_name: "path".into(),
        });
    }
    check_start(robot, start)?;
    rule.check(robot.n_joints())?;
    let estimate = count_samples(path, params)?;
    let mut rec = Recorder::new(path, start, estimate);
    let mut f = Follower::new(robot, rule, params, start)?;

    // The start: solve waypoint 0 from the given joints (they choose the branch; the thesis's
    // joint table is printed to 4 digits, so its first row is close to, not on, the pose).
    let first = path.waypoints[0].pose;
    let outcome = match &path.waypoints[0].joints {
        // A commanded first joint target: the program starts there, whatever the branch.
        Some(q) => f.commanded(q, &first)?,
        None => f.far_solve(&first, None)?,
    };
    rec.record(&mut f, 0, Some(0), &first, &outcome, false)?;
    rec.end_waypoint();
    progress(rec.samples.len(), estimate);
    let mut checked = 0;
    let mut infeasible = |rec: &Recorder| {
        let found = rec.samples[checked..]
            .iter()
            .enumerate()
            .any(|(k, s)| crate::verdict::sample_has_reason(s, params, checked + k == 0));
        checked = rec.samples.len();
        found
    };
    let mut stopped = None;
    if stop_at_infeasible && infeasible(&rec) {
        stopped = Some(0);
    }

    for j in 1..path.len() {
        if stopped.is_some() {
            break;
        }
        match path.waypoints[j].move_type {
            MoveType::Linear => follow_linear(&mut f, &mut rec, path, j)?,
            MoveType::Joint => follow_joint_move(&mut f, &mut rec, path, j)?,
        }
        rec.end_waypoint();
        progress(rec.samples.len(), estimate.max(rec.samples.len()));
        if stop_at_infeasible && infeasible(&rec) {
            stopped = Some(j);
        }
    }

    let regen = rec.into_regeneration(robot, (path, start), params, rule.name());
    Ok((regen, stopped))
}

impl Recorder {
    /// The regeneration these records make of `path` followed from `start` by `robot` with
    /// the rule named `rule`.
    fn into_regeneration(
        self,
        robot: &Robot,
        (path, start): (&Path, &[f64]),
        params: &Params,
        rule: &str,
    ) -> Regeneration {
        Regeneration {
            n_joints: robot.n_joints(),
            samples: self.samples,
            joints: self.joints,
            waypoint_samples: self.waypoint_samples,
            start_joints: start.to_vec(),
            path: path.clone(),
            params: params.clone(),
            rule: rule.to_string(),
            revolute: robot
                .joints()
                .iter()
                .map(|j| j.kind == robocal_kinematics::JointKind::Revolute)
                .collect(),
            velocity_limits: robot.limits().map(|l| l.velocity).collect(),
        }
    }
}

/// The samples of the linear move into waypoint `j`: one warm-started tracking solve each.
fn follow_linear<R: StepRule + ?Sized>(
    f: &mut Follower<'_, R>,
    rec: &mut Recorder,
    path: &Path,
    j: usize,
) -> Result<()> {
    let params = f.params;
    let to = path.waypoints[j].pose;
    let lm = LinearMove::new(
        &path.waypoints[j - 1].pose,
        &to,
        params.step_length_m,
        params.step_angle_rad,
    );
    for k in 1..=lm.samples {
        let desired = if k == lm.samples { to } else { lm.sample(k) };
        let wp = (k == lm.samples).then_some(j);
        let mut outcome = track_sample(f, &desired, wp.is_some())?;
        // A linear move into a joint target: the controller moves to the pose of the commanded
        // joints, which must themselves be allowed.
        if let (Some(_), Some(q)) = (wp, &path.waypoints[j].joints)
            && !commanded_joints(f.tracker.robot(), q, f.tracker.joints())?.1
        {
            outcome.converged = false;
            outcome.clamped = true;
        }
        rec.record(f, j, wp, &desired, &outcome, false)?;
    }
    Ok(())
}

/// One sample of a linear move: a warm-started tracking solve, with recovery from unreachable
/// stretches.
///
/// A sample beyond the allowed deviation starts or continues a *lost stretch*. In it, every
/// [`REACH_TEST_EVERY`] samples and at every waypoint the pose is tested for IK solutions
/// near the last good joints: when there is none the sample is recorded unreachable and the
/// tracker is put back on the last good joints (so the unreachable poses do not drag the arm
/// into a wild configuration); when there is one after an unreachable pose, the tracker is
/// re-seeded on it (the branch nearest the last good joints) and the path goes on from there.
/// A stretch that is only damped (near a singularity, all poses reachable) is left to the
/// closed loop, as the thesis does.
fn track_sample<R: StepRule + ?Sized>(
    f: &mut Follower<'_, R>,
    desired: &Isometry3<f64>,
    waypoint: bool,
) -> Result<Outcome> {
    // A pose beyond the reach bound has no IK solution: recorded unreachable from the last
    // good joints at the cost of one FK, without iterations or a branch search (which cost
    // about a thousand feasible samples each).
    if f.beyond_reach(desired, f.params.max_deviation_position_m) {
        f.lost += 1;
        f.in_unreachable = true;
        if f.tracker.joints() != f.last_good.as_slice() {
            let last_good = std::mem::take(&mut f.last_good);
            let set = f.tracker.set_joints(&last_good);
            f.last_good = last_good;
            set?;
        }
        let mut o = Outcome::of(f.tracker.measure(desired)?);
        o.iterations = 0;
        o.reachable = Some(false);
        return Ok(o);
    }
    let mut outcome = Outcome::of(f.tracker.track(desired)?);
    let beyond = outcome.position_error > f.params.max_deviation_position_m
        || outcome.rotation_error > f.params.max_deviation_rotation_rad;
    if !beyond {
        f.lost = 0;
        f.in_unreachable = false;
        if outcome.converged {
            f.last_good.clear();
            f.last_good.extend_from_slice(f.tracker.joints());
        }
        if waypoint && !outcome.converged {
            let here = f.q().to_vec();
            outcome.reachable = Some(f.nearest(desired, &here)?.is_some());
        }
        return Ok(outcome);
    }
    f.lost += 1;
    if !(waypoint || f.lost % REACH_TEST_EVERY == 1) {
        return Ok(outcome);
    }
    let reference = f.last_good.clone();
    match f.nearest(desired, &reference)? {
        None => {
            f.in_unreachable = true;
            f.tracker.set_joints(&reference)?;
            let mut o = Outcome::of(f.tracker.measure(desired)?);
            o.iterations = outcome.iterations;
            o.damping = outcome.damping;
            o.clamped = outcome.clamped;
            o.reachable = Some(false);
            Ok(o)
        }
        Some(q) if f.in_unreachable => {
            f.tracker.set_joints(&q)?;
            let mut o = Outcome::of(f.tracker.measure(desired)?);
            o.iterations = outcome.iterations;
            o.damping = outcome.damping;
            o.reachable = Some(true);
            if o.converged {
                f.lost = 0;
                f.in_unreachable = false;
                f.last_good.clear();
                f.last_good.extend_from_slice(&q);
            }
            Ok(o)
        }
        Some(_) => {
            outcome.reachable = Some(true);
            Ok(outcome)
        }
    }
}

/// The joint move into waypoint `j`: a far solve of its end (nearest branch as a fallback),
/// then linear interpolation in joint space, at most `joint_move_step_rad` per sample.
fn follow_joint_move<R: StepRule + ?Sized>(
    f: &mut Follower<'_, R>,
    rec: &mut Recorder,
    path: &Path,
    j: usize,
) -> Result<()> {
    let to = path.waypoints[j].pose;
    let q_from = f.q().to_vec();
    let outcome = match &path.waypoints[j].joints {
        // A joint target ends at the joints the program commands (its branch), not re-solved.
        Some(q) => f.commanded(q, &to)?,
        None => f.far_solve(&to, Some(&q_from))?,
    };
    let q_to = f.q().to_vec();
    let span = q_from
        .iter()
        .zip(&q_to)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let steps = (span / f.params.joint_move_step_rad).ceil().max(1.0);
    let total = rec.samples.len() as f64 + steps;
    if total.is_nan() || total > MAX_SAMPLES_PER_PATH as f64 {
        return Err(too_many(path, j, steps));
    }
    let steps = steps as usize;
    let mut q = vec![0.0; q_from.len()];
    for k in 1..steps {
        let t = k as f64 / steps as f64;
        for i in 0..q.len() {
            q[i] = (q_from[i] + t * (q_to[i] - q_from[i]))
                .max(f.lower[i])
                .min(f.upper[i]);
        }
        f.tracker.set_joints(&q)?;
        let here = to_public(f.tracker.tcp());
        rec.record(f, j, None, &here, &Outcome::INTERPOLATED, true)?;
    }
    f.tracker.set_joints(&q_to)?;
    rec.record(f, j, Some(j), &to, &outcome, false)
}
