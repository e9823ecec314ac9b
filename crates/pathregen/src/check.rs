//! Following a path with closed-loop IK: the per-sample record and the regenerated path.
//!
//! Each sample is one warm-started closed-loop IK solve (thesis Algorithm 1, eq 3.18):
//!
//! `q <- q + J*(q) K e(q)`, repeated until `|e_p| <= epsilon_p` and `|e_r| <= epsilon_r` or
//! `M` iterations, where `J*` is the step rule (by default weighted DLS with eq 3.17 damping)
//! and `e = [p_t - p; log(R_t R^T)]`. Joints are clamped into their limits after each step.
//!
//! The hot loop allocates nothing: the Jacobian buffer, the joint vectors and the record
//! vectors are allocated once per path. Per sample it costs one FK-plus-Jacobian evaluation
//! and one step per iteration, and one `J J^T` Cholesky factorisation for the record: `W` is
//! the product of the factor's diagonal (`sqrt(det(J J^T)) = prod diag(L)`), and `sigma_min`
//! is estimated by inverse iteration on the same factor, warm-started from the previous
//! sample's eigenvector (three solves; the Rayleigh quotient is an upper bound of
//! `sigma_min^2`, and is exact in the limit). [`Params::exact_min_singular_value`] switches to
//! a full eigen-decomposition.

use nalgebra::{
    Cholesky, Isometry3, IsometryMatrix3, Matrix6xX, SymmetricEigen, UnitQuaternion, Vector6,
};
use robocal_ik::{ErrorMeasure, StepRule, pose_errors};
use robocal_kinematics::{Robot, jacobian_svd, jjt, yoshikawa};

use crate::branch::{nearest_solution, solve_far};
use crate::error::{PathError, Result};
use crate::params::Params;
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

/// The result of one IK solve.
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

/// The allocation-free sample solver: joints, Jacobian and TCP of the current configuration.
struct Follower<'a, R: StepRule + ?Sized> {
    robot: &'a Robot,
    rule: &'a R,
    params: &'a Params,
    q: Vec<f64>,
    dq: Vec<f64>,
    jac: Matrix6xX<f64>,
    tcp: IsometryMatrix3<f64>,
    eigvec: Vector6<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

fn to_matrix(iso: &Isometry3<f64>) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(iso.translation, iso.rotation.to_rotation_matrix())
}

fn to_public(iso: &IsometryMatrix3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        iso.translation,
        UnitQuaternion::from_rotation_matrix(&iso.rotation),
    )
}

impl<'a, R: StepRule + ?Sized> Follower<'a, R> {
    fn new(robot: &'a Robot, rule: &'a R, params: &'a Params, q0: &[f64]) -> Result<Self> {
        let n = robot.n_joints();
        let mut f = Follower {
            robot,
            rule,
            params,
            q: q0.to_vec(),
            dq: vec![0.0; n],
            jac: Matrix6xX::zeros(n),
            tcp: IsometryMatrix3::identity(),
            eigvec: Vector6::repeat(1.0 / 6f64.sqrt()),
            lower: robot.limits().map(|l| l.lower).collect(),
            upper: robot.limits().map(|l| l.upper).collect(),
        };
        f.evaluate()?;
        Ok(f)
    }

    /// FK and the Jacobian the step rule needs, at `self.q`.
    #[inline]
    fn evaluate(&mut self) -> Result<()> {
        self.tcp = match self.params.error_measure {
            ErrorMeasure::RpyDifference => self
                .robot
                .analytic_jacobian_rpy_into(&self.q, &mut self.jac)?,
            _ => self.robot.fk_jacobian_into(&self.q, &mut self.jac)?,
        };
        Ok(())
    }

    fn set_joints(&mut self, q: &[f64]) -> Result<()> {
        self.q.copy_from_slice(q);
        self.evaluate()
    }

    /// Closed-loop IK from the current joints to `target`.
    #[inline]
    fn solve(&mut self, target: &IsometryMatrix3<f64>, max_iterations: usize) -> Result<Outcome> {
        let p = self.params;
        let mut out = Outcome {
            iterations: 0,
            damping: 0.0,
            converged: false,
            clamped: false,
            position_error: f64::INFINITY,
            rotation_error: f64::INFINITY,
            reachable: None,
        };
        loop {
            let (e, pe, re) = match p.error_measure {
                ErrorMeasure::Geometric => {
                    let e = ErrorMeasure::Geometric.error(&self.tcp, target);
                    let pe = e.fixed_rows::<3>(0).norm();
                    let re = e.fixed_rows::<3>(3).norm();
                    (e, pe, re)
                }
                measure => {
                    let (pe, re) = pose_errors(&self.tcp, target);
                    (measure.error(&self.tcp, target), pe, re)
                }
            };
            out.position_error = pe;
            out.rotation_error = re;
            if pe <= p.epsilon_position_m && re <= p.epsilon_rotation_rad {
                out.converged = true;
                return Ok(out);
            }
            if out.iterations as usize >= max_iterations {
                return Ok(out);
            }
            let info = match self.rule.step(&self.jac, &(e * p.gain), &mut self.dq) {
                Ok(info) => info,
                // An undamped rule at a singular Jacobian cannot move: the sample stays where
                // it is and is reported as not converged, as a user would want it.
                Err(robocal_ik::IkError::SingularJacobian { .. }) => return Ok(out),
                Err(other) => return Err(PathError::Ik(other)),
            };
            out.damping = out.damping.max(info.damping);
            out.iterations += 1;
            for i in 0..self.q.len() {
                let v = self.q[i] + self.dq[i];
                let c = v.max(self.lower[i]).min(self.upper[i]);
                if c != v {
                    out.clamped = true;
                }
                self.q[i] = c;
            }
            match self.evaluate() {
                Ok(()) => {}
                // The RPY Jacobian is undefined at pitch +-90 deg: the thesis form cannot go on.
                Err(PathError::Kinematics(
                    robocal_kinematics::KinematicsError::RepresentationSingularity { .. },
                )) => {
                    self.tcp = self.robot.fk_matrix(&self.q)?;
                    let (pe, re) = pose_errors(&self.tcp, target);
                    out.position_error = pe;
                    out.rotation_error = re;
                    return Ok(out);
                }
                Err(other) => return Err(other),
            }
        }
    }

    /// `(W, sigma_min)` at the current joints, of the geometric Jacobian.
    fn measure(&mut self) -> Result<(f64, f64)> {
        if self.params.error_measure != ErrorMeasure::Geometric {
            // The step used the analytic Jacobian: measure on the geometric one.
            let mut j = Matrix6xX::zeros(self.q.len());
            self.robot.fk_jacobian_into(&self.q, &mut j)?;
            return Ok(self.measure_of(&j));
        }
        let j = std::mem::replace(&mut self.jac, Matrix6xX::zeros(0));
        let out = self.measure_of(&j);
        self.jac = j;
        Ok(out)
    }

    fn measure_of(&mut self, j: &Matrix6xX<f64>) -> (f64, f64) {
        if j.ncols() < 6 {
            let svd = jacobian_svd(j);
            let count = svd.count;
            return (
                yoshikawa(j),
                if count > 0 {
                    svd.singular_values[count - 1]
                } else {
                    0.0
                },
            );
        }
        let a = jjt(j);
        let Some(chol) = Cholesky::new(a) else {
            return (0.0, 0.0);
        };
        let w: f64 = chol.l_dirty().diagonal().iter().product();
        if self.params.exact_min_singular_value {
            let eig = SymmetricEigen::new(a);
            return (w, eig.eigenvalues.min().max(0.0).sqrt());
        }
        let mut x = self.eigvec;
        let mut lambda = f64::INFINITY;
        for _ in 0..3 {
            let y = chol.solve(&x);
            let yy = y.norm_squared();
            if !(yy.is_finite() && yy > 0.0) {
                break;
            }
            lambda = x.dot(&y) / yy;
            x = y / yy.sqrt();
        }
        if x.iter().all(|v| v.is_finite()) {
            self.eigvec = x;
        }
        (w, lambda.max(0.0).sqrt())
    }

    fn distance_to_limits(&self) -> f64 {
        self.q
            .iter()
            .zip(self.lower.iter().zip(&self.upper))
            .map(|(v, (lo, hi))| (v - lo).min(hi - v))
            .fold(f64::INFINITY, f64::min)
    }
}

/// Solves `target` from the follower's joints with a far solve (the path's rule, joint-step
/// cap, `max_iterations_far`); when that fails and `fallback_near` is given, takes the distinct
/// IK solution nearest to it (the configuration a controller's joint move would choose).
fn far_solve<R: StepRule + ?Sized>(
    f: &mut Follower<'_, R>,
    target: &Isometry3<f64>,
    fallback_near: Option<&[f64]>,
) -> Result<Outcome> {
    let sol = solve_far(f.robot, f.rule, f.params, target, &f.q.clone())?;
    let mut q = sol.q;
    let mut reachable = None;
    if !sol.converged {
        let reference = fallback_near.map_or_else(|| f.q.clone(), <[f64]>::to_vec);
        let near = nearest_solution(f.robot, target, f.params, &reference)?;
        reachable = Some(near.is_some());
        if let (Some(near), Some(_)) = (near, fallback_near) {
            q = near;
        }
    }
    f.set_joints(&q)?;
    let mut outcome = f.solve(&to_matrix(target), 0)?;
    outcome.reachable = reachable;
    outcome.iterations = sol.iterations.min(u32::MAX as usize) as u32;
    outcome.damping = sol.max_damping;
    outcome.clamped = !outcome.converged && f.distance_to_limits() <= 0.0;
    Ok(outcome)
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
                field: format!("q[{i}]"),
            });
        }
        if !joint.limits.contains(*v) {
            return Err(PathError::StartOutsideLimits {
                joint_idx: i,
                joint: joint.name.clone(),
                value: *v,
                lower: joint.limits.lower,
                upper: joint.limits.upper,
            });
        }
    }
    Ok(())
}

/// Estimated number of samples (exact for linear moves; joint moves count one sample per
/// waypoint until solved), for preallocation and progress.
fn estimate_samples(path: &Path, params: &Params) -> usize {
    1 + path
        .waypoints
        .windows(2)
        .map(|w| match w[1].move_type {
            MoveType::Linear => {
                LinearMove::new(
                    &w[0].pose,
                    &w[1].pose,
                    params.step_length_m,
                    params.step_angle_rad,
                )
                .samples
            }
            MoveType::Joint => 64,
        })
        .sum::<usize>()
}

/// Follows `path` from the joints `start` with the parameters' default step rule (weighted DLS
/// with eq 3.17 damping).
///
/// # Errors
/// Bad input: an empty path, start joints of the wrong length, non-finite or outside the
/// limits, invalid parameters. An infeasible path is *not* an error: see the verdict.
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
    let rule = params.default_rule();
    follow_path_with(robot, path, start, params, &rule, &mut |_, _| {})
}

/// Follows `path` from `start` with any step rule from `robocal_ik`, calling
/// `progress(samples_done, samples_estimated)` after every segment.
///
/// # Errors
/// As [`follow_path`], and the step rule's own check (e.g. Newton-Raphson on 7 joints).
pub fn follow_path_with<R: StepRule + ?Sized>(
    robot: &Robot,
    path: &Path,
    start: &[f64],
    params: &Params,
    rule: &R,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Regeneration> {
    params.validate()?;
    if path.is_empty() {
        return Err(PathError::EmptyPath {
            source_name: "path".into(),
        });
    }
    check_start(robot, start)?;
    rule.check(robot.n_joints())?;
    let n = robot.n_joints();
    let estimate = estimate_samples(path, params);
    let mut samples: Vec<Sample> = Vec::with_capacity(estimate);
    let mut joints: Vec<f64> = Vec::with_capacity(estimate * n);
    let mut waypoint_samples = Vec::with_capacity(path.len());
    let mut f = Follower::new(robot, rule, params, start)?;
    let mut prev_q = start.to_vec();
    let mut prev_desired = path.waypoints[0].pose.translation.vector;
    let mut s = 0.0;

    let mut record = |f: &mut Follower<'_, R>,
                      samples: &mut Vec<Sample>,
                      joints: &mut Vec<f64>,
                      prev_q: &mut Vec<f64>,
                      segment: usize,
                      waypoint: Option<usize>,
                      desired: &Isometry3<f64>,
                      outcome: &Outcome,
                      joint_move: bool|
     -> Result<()> {
        let (w, sigma) = f.measure()?;
        s += (desired.translation.vector - prev_desired).norm();
        prev_desired = desired.translation.vector;
        let step =
            f.q.iter()
                .zip(prev_q.iter())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
        prev_q.copy_from_slice(&f.q);
        joints.extend_from_slice(&f.q);
        samples.push(Sample {
            segment,
            waypoint,
            path_length_m: s,
            desired: *desired,
            achieved: to_public(&f.tcp),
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
    };

    // The start: solve waypoint 0 from the given joints (they choose the branch; the thesis's
    // joint table is printed to 4 digits, so its first row is close to, not on, the pose).
    let first = path.waypoints[0].pose;
    let outcome = far_solve(&mut f, &first, None)?;
    waypoint_samples.push(0);
    record(
        &mut f,
        &mut samples,
        &mut joints,
        &mut prev_q,
        0,
        Some(0),
        &first,
        &outcome,
        false,
    )?;
    progress(samples.len(), estimate);

    for j in 1..path.len() {
        let from = path.waypoints[j - 1].pose;
        let to = path.waypoints[j].pose;
        match path.waypoints[j].move_type {
            MoveType::Linear => {
                let lm = LinearMove::new(&from, &to, params.step_length_m, params.step_angle_rad);
                for k in 1..=lm.samples {
                    let desired = if k == lm.samples { to } else { lm.sample(k) };
                    let mut outcome = f.solve(&to_matrix(&desired), params.max_iterations)?;
                    let wp = (k == lm.samples).then_some(j);
                    if wp.is_some() && !outcome.converged {
                        outcome.reachable =
                            Some(nearest_solution(robot, &desired, params, &f.q)?.is_some());
                    }
                    record(
                        &mut f,
                        &mut samples,
                        &mut joints,
                        &mut prev_q,
                        j,
                        wp,
                        &desired,
                        &outcome,
                        false,
                    )?;
                }
            }
            MoveType::Joint => {
                let q_from = f.q.clone();
                let outcome = far_solve(&mut f, &to, Some(&q_from))?;
                let q_to = f.q.clone();
                let span = q_from
                    .iter()
                    .zip(&q_to)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                let steps = ((span / params.joint_move_step_rad).ceil() as usize).max(1);
                let mut q = vec![0.0; n];
                for k in 1..steps {
                    let t = k as f64 / steps as f64;
                    for i in 0..n {
                        q[i] = q_from[i] + t * (q_to[i] - q_from[i]);
                    }
                    f.set_joints(&q)?;
                    let here = to_public(&f.tcp);
                    let interp = Outcome {
                        iterations: 0,
                        damping: 0.0,
                        converged: true,
                        clamped: false,
                        position_error: 0.0,
                        rotation_error: 0.0,
                        reachable: None,
                    };
                    record(
                        &mut f,
                        &mut samples,
                        &mut joints,
                        &mut prev_q,
                        j,
                        None,
                        &here,
                        &interp,
                        true,
                    )?;
                }
                f.set_joints(&q_to)?;
                record(
                    &mut f,
                    &mut samples,
                    &mut joints,
                    &mut prev_q,
                    j,
                    Some(j),
                    &to,
                    &outcome,
                    false,
                )?;
            }
        }
        waypoint_samples.push(samples.len() - 1);
        progress(samples.len(), estimate.max(samples.len()));
    }

    Ok(Regeneration {
        n_joints: n,
        samples,
        joints,
        waypoint_samples,
        start_joints: start.to_vec(),
        path: path.clone(),
        params: params.clone(),
        rule: rule.name().to_string(),
    })
}
