//! The closed-loop iterative solver that drives any [`StepRule`], and the [`IkSolver`] trait.

use nalgebra::{Isometry3, IsometryMatrix3, Matrix6xX, Vector6};
use robocal_kinematics::sym6::JjtFactor;
use robocal_kinematics::{JointKind, KinematicsError, Robot};

use crate::error::{IkError, Result, finite, positive};
use crate::measure::{ErrorMeasure, pose_errors};
use crate::rules::{StepInfo, StepRule};
use crate::solution::{IkSolution, Termination};

/// The one trait every solver implements: a target pose (world frame, TCP) and an optional
/// seed in, joints out.
pub trait IkSolver {
    /// Name for reports, e.g. `dls-manip` or `global-lm`.
    fn name(&self) -> String;

    /// The robot being solved for.
    fn robot(&self) -> &Robot;

    /// Runs the solver and returns its best attempt, converged or not.
    ///
    /// # Errors
    /// Bad input only: [`IkError::NonFinite`] (target or seed), [`IkError::SeedLength`],
    /// [`IkError::SeedOutsideLimits`].
    fn attempt(&mut self, target: &Isometry3<f64>, seed: Option<&[f64]>) -> Result<IkSolution>;

    /// Like [`IkSolver::attempt`], but a non-converged attempt is an error.
    ///
    /// # Errors
    /// As [`IkSolver::attempt`], and [`IkError::NotConverged`] carrying the best attempt.
    fn solve(&mut self, target: &Isometry3<f64>, seed: Option<&[f64]>) -> Result<IkSolution> {
        let solution = self.attempt(target, seed)?;
        if solution.converged {
            Ok(solution)
        } else {
            Err(IkError::NotConverged {
                iterations: solution.iterations,
                restarts: solution.restarts,
                position_error_m: solution.position_error_m,
                rotation_error_rad: solution.rotation_error_rad,
                best: Box::new(solution),
            })
        }
    }
}

impl<T: IkSolver + ?Sized> IkSolver for Box<T> {
    fn name(&self) -> String {
        (**self).name()
    }
    fn robot(&self) -> &Robot {
        (**self).robot()
    }
    fn attempt(&mut self, target: &Isometry3<f64>, seed: Option<&[f64]>) -> Result<IkSolution> {
        (**self).attempt(target, seed)
    }
}

/// How joint limits are enforced after each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JointLimitPolicy {
    /// `q <- clamp(q + dq, lower, upper)`: continuous, the right choice for path following.
    #[default]
    Clamp,
    /// For a revolute joint whose new value leaves its limits, try `q +- 2 pi` first (the
    /// same joint pose), then clamp. Helps random-restart solving; jumps by a full turn, so
    /// not for path following.
    WrapThenClamp,
}

/// Parameters of the closed-loop iteration `q <- limits(q + rule(J(q), K e(q)))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkConfig {
    /// Most steps per attempt.
    pub max_iterations: usize,
    /// Position tolerance, m (default `1e-6`).
    pub position_tolerance_m: f64,
    /// Rotation tolerance (angle of the residual rotation), rad (default `1e-6`).
    pub rotation_tolerance_rad: f64,
    /// The closed-loop gain `K` of thesis eq 3.18, `> 0` (default 1: a full Newton-type step).
    pub gain: f64,
    /// How the error `e` is formed (and hence which Jacobian is used).
    pub error_measure: ErrorMeasure,
    /// How joint limits are enforced.
    pub joint_limits: JointLimitPolicy,
    /// Largest change of any joint per step (rad or m); a longer step is scaled down as a
    /// whole, keeping its direction. `inf` disables it.
    pub max_joint_step: f64,
}

impl Default for IkConfig {
    fn default() -> Self {
        IkConfig {
            max_iterations: 100,
            position_tolerance_m: 1e-6,
            rotation_tolerance_rad: 1e-6,
            gain: 1.0,
            error_measure: ErrorMeasure::Geometric,
            joint_limits: JointLimitPolicy::Clamp,
            max_joint_step: f64::INFINITY,
        }
    }
}

impl IkConfig {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`IkError::InvalidConfig`] naming the field.
    pub fn validate(&self) -> Result<()> {
        positive("position_tolerance_m", self.position_tolerance_m, false)?;
        positive("rotation_tolerance_rad", self.rotation_tolerance_rad, false)?;
        positive("gain", self.gain, false)?;
        if self.max_joint_step.is_nan() || self.max_joint_step <= 0.0 {
            return Err(IkError::InvalidConfig {
                field: "max_joint_step".into(),
                reason: format!("must be > 0 (got {})", self.max_joint_step),
            });
        }
        Ok(())
    }
}

/// Statistics of one attempt; the joints are in the workspace's `best` buffer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AttemptStats {
    pub converged: bool,
    pub iterations: usize,
    pub position_error_m: f64,
    pub rotation_error_rad: f64,
    pub min_manipulability: f64,
    pub max_damping: f64,
    pub clamped: bool,
    pub termination: Termination,
}

/// How [`IterativeSolver::iterate`] runs: a restart attempt or a tracking step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LoopMode {
    /// `self.tcp` / `self.jacobian` already belong to `self.q`: skip the first evaluation.
    pub warm: bool,
    /// Keep and return the best iterate (else the last).
    pub keep_best: bool,
    /// Stop when no joint moves by more than this (rad or m).
    pub stall: f64,
    /// Early abandonment (global solver only).
    pub abandon: Option<Abandon>,
}

impl LoopMode {
    /// One attempt from a cold seed: best iterate, stop at a step below 1e-15.
    pub(crate) fn attempt(abandon: Option<Abandon>) -> Self {
        LoopMode {
            warm: false,
            keep_best: true,
            stall: 1e-15,
            abandon,
        }
    }

    /// A tracking step from the warm state: the last iterate; stops only when the joints do
    /// not change at all (the next step would repeat this one exactly).
    pub(crate) fn track() -> Self {
        LoopMode {
            warm: true,
            keep_best: false,
            stall: 0.0,
            abandon: None,
        }
    }
}

/// Closed-loop IK (thesis eq 3.18-3.19, Algorithm 1) driving any [`StepRule`]:
///
/// `e_k = e(q_k)`, `dq_k = rule(J(q_k), K e_k)`, `q_{k+1} = limits(q_k + dq_k)`,
///
/// until `|dp| <= tol_p` and `angle <= tol_r`, re-checked with FK, or `max_iterations`.
/// Buffers (Jacobian, `q`, `dq`, best `q`) live in the solver, so a solve allocates only the
/// returned joint vector, never inside the iteration.
#[derive(Debug, Clone)]
pub struct IterativeSolver<R> {
    robot: Robot,
    rule: R,
    config: IkConfig,
    lower: Vec<f64>,
    upper: Vec<f64>,
    revolute: Vec<bool>,
    pub(crate) jacobian: Matrix6xX<f64>,
    pub(crate) q: Vec<f64>,
    dq: Vec<f64>,
    /// The TCP pose at `q` (valid after [`IterativeSolver::iterate`]).
    pub(crate) tcp: IsometryMatrix3<f64>,
    pub(crate) best: Vec<f64>,
    /// Early abandonment of hopeless attempts (set by the global solver only).
    pub(crate) abandon: Option<Abandon>,
    /// `J J^T` of `jacobian` and its factor when a caller computed them for it (the tracker's
    /// record); the next step then does not form them again. Cleared by every evaluation.
    pub(crate) prefactor: Option<JjtFactor>,
    /// `jacobian` holds the joint origins and axes of the last FK pass
    /// ([`Robot::fk_axes_into`]), not yet the Jacobian: see [`IterativeSolver::evaluate_pose`].
    axes_only: bool,
}

/// When an attempt is given up before `max_iterations`: at iteration `k >= window`, if the
/// score `max(pe / tol_p, re / tol_r)` is not below `ratio` times the score `window` iterations
/// earlier, the attempt is not converging at a useful rate and a restart is cheaper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Abandon {
    /// Iterations over which progress is judged (at most [`Abandon::MAX_WINDOW`]).
    pub window: usize,
    /// Required reduction of the score over `window` iterations, in `(0, 1]`.
    pub ratio: f64,
}

impl Abandon {
    /// Longest window (the score history lives on the stack).
    pub(crate) const MAX_WINDOW: usize = 8;
}

/// What one run of [`IterativeSolver::iterate`] tracks besides the joints, on the stack.
#[derive(Debug, Clone, Copy)]
struct LoopTrace {
    /// The score of the best iterate and its (position, rotation) errors.
    best_score: f64,
    best_errors: (f64, f64),
    /// The errors of the last iterate.
    last_errors: (f64, f64),
    /// The smallest `W` and largest damping of the steps taken.
    min_w: f64,
    max_mu: f64,
    /// Whether a step was clamped at a joint limit.
    clamped: bool,
    /// Steps taken.
    iterations: usize,
}

impl LoopTrace {
    /// Nothing seen yet.
    #[inline(always)]
    fn new() -> Self {
        LoopTrace {
            best_score: f64::INFINITY,
            best_errors: (f64::INFINITY, f64::INFINITY),
            last_errors: (f64::INFINITY, f64::INFINITY),
            min_w: f64::INFINITY,
            max_mu: 0.0,
            clamped: false,
            iterations: 0,
        }
    }

    /// The statistics of the attempt: the errors of the best iterate with `keep_best`, else
    /// of the last.
    #[inline(always)]
    fn stats(&self, keep_best: bool, termination: Termination) -> AttemptStats {
        let (position_error_m, rotation_error_rad) = if keep_best {
            self.best_errors
        } else {
            self.last_errors
        };
        AttemptStats {
            converged: termination == Termination::Converged,
            iterations: self.iterations,
            position_error_m,
            rotation_error_rad,
            min_manipulability: self.min_w,
            max_damping: self.max_mu,
            clamped: self.clamped,
            termination,
        }
    }
}

/// The score history of [`Abandon`] over one attempt, on the stack.
#[derive(Debug, Clone, Copy)]
struct AbandonWindow {
    window: usize,
    ratio: f64,
    history: [f64; Abandon::MAX_WINDOW],
}

impl AbandonWindow {
    /// An empty history for `abandon`, its window clamped to `1..=MAX_WINDOW`.
    #[inline(always)]
    fn new(abandon: Abandon) -> Self {
        AbandonWindow {
            window: abandon.window.clamp(1, Abandon::MAX_WINDOW),
            ratio: abandon.ratio,
            history: [f64::INFINITY; Abandon::MAX_WINDOW],
        }
    }

    /// Whether the attempt is given up at iteration `iterations` with error `score`: the
    /// score is not below `ratio` times the score `window` iterations earlier. Records the
    /// score otherwise.
    #[inline(always)]
    fn gives_up(&mut self, iterations: usize, score: f64) -> bool {
        let slot = iterations % self.window;
        if iterations >= self.window && score > self.ratio * self.history[slot] {
            return true;
        }
        self.history[slot] = score;
        false
    }
}

impl<R: StepRule> IterativeSolver<R> {
    /// A solver for `robot` with step rule `rule`.
    ///
    /// # Errors
    /// [`IkError::UnsupportedChain`] when the rule cannot drive the chain, and
    /// [`IkError::InvalidConfig`] for bad rule or solver parameters.
    pub fn new(robot: Robot, rule: R, config: IkConfig) -> Result<Self> {
        config.validate()?;
        let n = robot.n_joints();
        rule.check(n)?;
        let lower = robot.joints().iter().map(|j| j.limits.lower).collect();
        let upper = robot.joints().iter().map(|j| j.limits.upper).collect();
        let revolute = robot
            .joints()
            .iter()
            .map(|j| j.kind == JointKind::Revolute)
            .collect();
        Ok(IterativeSolver {
            robot,
            rule,
            config,
            lower,
            upper,
            revolute,
            jacobian: Matrix6xX::zeros(n),
            q: vec![0.0; n],
            dq: vec![0.0; n],
            tcp: IsometryMatrix3::identity(),
            best: vec![0.0; n],
            abandon: None,
            prefactor: None,
            axes_only: false,
        })
    }

    /// The step rule.
    pub fn rule(&self) -> &R {
        &self.rule
    }

    /// The configuration.
    pub fn config(&self) -> &IkConfig {
        &self.config
    }

    /// Replaces the configuration.
    ///
    /// # Errors
    /// [`IkError::InvalidConfig`].
    pub fn set_config(&mut self, config: IkConfig) -> Result<()> {
        config.validate()?;
        self.config = config;
        Ok(())
    }

    /// The seed used when none is given: the middle of each joint's limits (0 where a joint
    /// is unlimited).
    pub fn default_seed(&self) -> Vec<f64> {
        self.lower
            .iter()
            .zip(&self.upper)
            .map(|(l, u)| {
                if l.is_finite() && u.is_finite() {
                    0.5 * (l + u)
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Checks a target and converts it to the rotation-matrix form of the hot loop.
    pub(crate) fn check_target(target: &Isometry3<f64>) -> Result<IsometryMatrix3<f64>> {
        let values = target
            .translation
            .vector
            .iter()
            .chain(&target.rotation.coords);
        // One pass without an early exit for the common case; the loops below name the field.
        if !values.fold(true, |ok, v| ok & v.is_finite()) {
            for (k, v) in target.translation.vector.iter().enumerate() {
                finite(|| format!("target.translation[{k}]"), *v)?;
            }
            for (k, v) in target.rotation.coords.iter().enumerate() {
                finite(|| format!("target.rotation[{k}]"), *v)?;
            }
        }
        Ok(IsometryMatrix3::from_parts(
            target.translation,
            target.rotation.to_rotation_matrix(),
        ))
    }

    /// Checks a seed's length, finiteness and limits.
    pub(crate) fn check_seed(&self, seed: &[f64]) -> Result<()> {
        let n = self.robot.n_joints();
        if seed.len() != n {
            return Err(IkError::SeedLength {
                expected: n,
                got: seed.len(),
            });
        }
        // One pass without an early exit for the common case (every value finite and within
        // its limits); the loop below names the first that is not.
        let limits = self.lower.iter().zip(&self.upper);
        if seed.iter().zip(limits).fold(true, |ok, (v, (l, u))| {
            ok & v.is_finite() & (v >= l) & (v <= u)
        }) {
            return Ok(());
        }
        for (k, v) in seed.iter().enumerate() {
            finite(|| format!("seed[{k}]"), *v)?;
            if !(*v >= self.lower[k] && *v <= self.upper[k]) {
                return Err(IkError::SeedOutsideLimits {
                    joint_idx: k,
                    joint: self.robot.joints()[k].name.clone(),
                    kind: self.robot.joints()[k].kind,
                    value: *v,
                    lower: self.lower[k],
                    upper: self.upper[k],
                });
            }
        }
        Ok(())
    }

    /// One attempt from `seed` (already checked) to `target`; the best joints end up in
    /// `self.best`. Allocation-free.
    pub(crate) fn run(&mut self, target: &IsometryMatrix3<f64>, seed: &[f64]) -> AttemptStats {
        self.q.copy_from_slice(seed);
        let config = self.config;
        self.iterate(target, &config, LoopMode::attempt(self.abandon))
    }

    /// FK and the Jacobian the error measure needs, at `self.q`, into `self.tcp` and
    /// `self.jacobian`. `Ok(true)` when the RPY rates are undefined here (the pose is valid,
    /// the Jacobian is not); `Err` only for joints FK rejects (never for checked joints).
    #[inline]
    pub(crate) fn evaluate(
        &mut self,
        measure: ErrorMeasure,
    ) -> std::result::Result<bool, KinematicsError> {
        self.prefactor = None;
        self.axes_only = false;
        let tcp = match measure {
            ErrorMeasure::Geometric => self.robot.fk_jacobian_into(&self.q, &mut self.jacobian),
            ErrorMeasure::RpyDifference => self
                .robot
                .analytic_jacobian_rpy_into(&self.q, &mut self.jacobian),
        };
        match tcp {
            Ok(t) => {
                self.tcp = t;
                Ok(false)
            }
            Err(KinematicsError::RepresentationSingularity { .. }) => {
                // FK itself is fine here; only the RPY rates are undefined.
                self.tcp = self.robot.fk_matrix(&self.q)?;
                Ok(true)
            }
            Err(other) => Err(other),
        }
    }

    /// [`IterativeSolver::evaluate`] as far as the convergence check needs: with the geometric
    /// error, FK and the joint axes only ([`Robot::fk_axes_into`]), the Jacobian following in
    /// [`IterativeSolver::complete_jacobian`] when a step is taken; so the last evaluation of a
    /// converged solve, whose only use is the check, costs no Jacobian.
    #[inline]
    fn evaluate_pose(
        &mut self,
        measure: ErrorMeasure,
    ) -> std::result::Result<bool, KinematicsError> {
        match measure {
            ErrorMeasure::Geometric => {
                self.prefactor = None;
                self.tcp = self.robot.fk_axes_into(&self.q, &mut self.jacobian)?;
                self.axes_only = true;
                Ok(false)
            }
            ErrorMeasure::RpyDifference => self.evaluate(measure),
        }
    }

    /// Finishes the Jacobian of [`IterativeSolver::evaluate_pose`] (nothing to do when it is
    /// complete already); the same numbers as [`IterativeSolver::evaluate`] gives.
    #[inline]
    fn complete_jacobian(&mut self) {
        if self.axes_only {
            self.robot
                .complete_jacobian(&self.tcp.translation.vector, &mut self.jacobian);
            self.axes_only = false;
        }
    }

    /// `q <- limits(q + dq)` under `policy`; returns the largest joint change and whether a
    /// joint was clamped at a limit.
    #[inline]
    fn apply_step(&mut self, policy: JointLimitPolicy) -> (f64, bool) {
        let mut moved = 0.0_f64;
        let mut clamped = false;
        let limits = self.lower.iter().zip(&self.upper).zip(&self.revolute);
        for ((q, &dq), ((&lower, &upper), &revolute)) in self.q.iter_mut().zip(&self.dq).zip(limits)
        {
            let old = *q;
            let mut v = old + dq;
            if !(v >= lower && v <= upper) {
                if policy == JointLimitPolicy::WrapThenClamp && revolute {
                    let tau = std::f64::consts::TAU;
                    if v - tau >= lower && v - tau <= upper {
                        v -= tau;
                    } else if v + tau >= lower && v + tau <= upper {
                        v += tau;
                    }
                }
                let c = v.max(lower).min(upper);
                clamped |= c != v;
                v = c;
            }
            // `max` without its NaN handling: a NaN change fails the comparison and leaves
            // `moved` as `max` would.
            let change = (v - old).abs();
            if change > moved {
                moved = change;
            }
            *q = v;
        }
        (moved, clamped)
    }

    /// The one closed loop of the crate (thesis eq 3.18, Algorithm 1), from the joints in
    /// `self.q`:
    ///
    /// evaluate FK and `J` (skipped on the first pass when `mode.warm`: the tracking case,
    /// where `self.tcp` and `self.jacobian` already belong to `self.q`), measure the error,
    /// stop when within tolerance, at an RPY representation singularity, at
    /// `max_iterations` or when abandoned; otherwise step with the rule, cap the step, apply
    /// the joint-limit policy, and stop when the joints no longer move.
    ///
    /// With `mode.keep_best` the best iterate is kept in `self.best` and its errors are
    /// returned (a restart solver wants the best point it saw); without it the last iterate
    /// is the answer (`self.q`, a continuous path follower wants where the joints are).
    /// On return `self.tcp` belongs to `self.q`, and without `mode.keep_best` (unless the RPY
    /// rates were undefined or the step diverged) so does `self.jacobian`; with it, the last
    /// evaluation may have stopped at the joint axes. Allocation-free.
    pub(crate) fn iterate(
        &mut self,
        target: &IsometryMatrix3<f64>,
        cfg: &IkConfig,
        mode: LoopMode,
    ) -> AttemptStats {
        if mode.keep_best {
            self.best.copy_from_slice(&self.q);
        }
        let mut trace = LoopTrace::new();
        let mut termination = Termination::MaxIterations;
        let mut abandon = mode.abandon.map(AbandonWindow::new);
        let mut evaluate = !mode.warm;
        loop {
            let rpy_singular = if evaluate {
                match self.evaluate_pose(cfg.error_measure) {
                    Ok(s) => s,
                    // q is checked and stays finite, so FK cannot fail otherwise.
                    Err(_) => {
                        termination = Termination::Diverged;
                        break;
                    }
                }
            } else {
                false
            };
            evaluate = true;
            let (e_geo, pe, re) = self.pose_error(target, cfg.error_measure);
            trace.last_errors = (pe, re);
            let score = (pe / cfg.position_tolerance_m).max(re / cfg.rotation_tolerance_rad);
            if mode.keep_best && score < trace.best_score {
                trace.best_score = score;
                trace.best_errors = (pe, re);
                self.best.copy_from_slice(&self.q);
            }
            if pe <= cfg.position_tolerance_m && re <= cfg.rotation_tolerance_rad {
                termination = Termination::Converged;
                break;
            }
            if rpy_singular {
                termination = Termination::RepresentationSingularity;
                break;
            }
            if trace.iterations >= cfg.max_iterations {
                break;
            }
            if let Some(window) = &mut abandon
                && window.gives_up(trace.iterations, score)
            {
                termination = Termination::Stalled;
                break;
            }
            self.complete_jacobian();
            let info = match self.rule_step(target, cfg, e_geo) {
                Ok(info) => info,
                Err(stop) => {
                    termination = stop;
                    break;
                }
            };
            trace.iterations += 1;
            trace.min_w = trace.min_w.min(info.manipulability);
            trace.max_mu = trace.max_mu.max(info.damping);
            self.cap_step(cfg.max_joint_step);
            let (moved, hit_limit) = self.apply_step(cfg.joint_limits);
            trace.clamped |= hit_limit;
            if moved <= mode.stall {
                termination = Termination::Stalled;
                break;
            }
        }
        if !mode.keep_best {
            // A tracker starts its next target from this Jacobian.
            self.complete_jacobian();
        }
        trace.stats(mode.keep_best, termination)
    }

    /// The error of the TCP pose `self.tcp` against `target`: `(e, |e_p|, |e_r|)` with the
    /// geometric error `e` (log-map rotation error) and its position and rotation norms, or,
    /// for the RPY difference, `e = 0` (formed only when a step needs it) and the position
    /// and rotation-angle errors.
    #[inline(always)]
    fn pose_error(
        &self,
        target: &IsometryMatrix3<f64>,
        measure: ErrorMeasure,
    ) -> (Vector6<f64>, f64, f64) {
        match measure {
            ErrorMeasure::Geometric => {
                let e_geo = ErrorMeasure::Geometric.error(&self.tcp, target);
                let (pe, re) = (
                    e_geo.fixed_rows::<3>(0).norm(),
                    e_geo.fixed_rows::<3>(3).norm(),
                );
                (e_geo, pe, re)
            }
            ErrorMeasure::RpyDifference => {
                let (pe, re) = pose_errors(&self.tcp, target);
                (Vector6::zeros(), pe, re)
            }
        }
    }

    /// `dq = rule(J, K e)` into `self.dq`, with the factor of `J J^T` a caller computed for
    /// this `J` when there is one (`e_geo` is the geometric error of
    /// [`IterativeSolver::pose_error`]; the RPY difference is formed here). The termination
    /// when there is no step: [`Termination::SingularJacobian`] when the rule fails,
    /// [`Termination::Diverged`] when the step overflows.
    #[inline(always)]
    fn rule_step(
        &mut self,
        target: &IsometryMatrix3<f64>,
        cfg: &IkConfig,
        e_geo: Vector6<f64>,
    ) -> std::result::Result<StepInfo, Termination> {
        let e = match cfg.error_measure {
            ErrorMeasure::Geometric => e_geo,
            ErrorMeasure::RpyDifference => ErrorMeasure::RpyDifference.error(&self.tcp, target),
        } * cfg.gain;
        let stepped = match &self.prefactor {
            Some(pre) => self
                .rule
                .step_prefactored(&self.jacobian, &e, &mut self.dq, pre),
            None => self.rule.step(&self.jacobian, &e, &mut self.dq),
        };
        let Ok(info) = stepped else {
            return Err(Termination::SingularJacobian);
        };
        if !self.dq.iter().all(|v| v.is_finite()) {
            // A target at an astronomical distance overflows the step: the joints stay
            // where they are and the target is reported as not reached.
            return Err(Termination::Diverged);
        }
        Ok(info)
    }

    /// Scales `self.dq` down as a whole so that no joint moves by more than `max_joint_step`
    /// (nothing to do when it is infinite).
    #[inline(always)]
    fn cap_step(&mut self, max_joint_step: f64) {
        if max_joint_step.is_finite() {
            let m = self.dq.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            if m > max_joint_step {
                let s = max_joint_step / m;
                self.dq.iter_mut().for_each(|v| *v *= s);
            }
        }
    }

    /// One closed-loop solve from `seed`, warm-started (the path-following call).
    ///
    /// # Errors
    /// As [`IkSolver::attempt`].
    pub fn attempt_from(&mut self, target: &Isometry3<f64>, seed: &[f64]) -> Result<IkSolution> {
        let target = Self::check_target(target)?;
        self.check_seed(seed)?;
        let stats = self.run(&target, seed);
        Ok(IkSolution {
            q: self.best.clone(),
            converged: stats.converged,
            iterations: stats.iterations,
            restarts: 0,
            position_error_m: stats.position_error_m,
            rotation_error_rad: stats.rotation_error_rad,
            min_manipulability: stats.min_manipulability,
            max_damping: stats.max_damping,
            termination: stats.termination,
        })
    }
}

impl<R: StepRule> IkSolver for IterativeSolver<R> {
    fn name(&self) -> String {
        self.rule.name().to_string()
    }
    fn robot(&self) -> &Robot {
        &self.robot
    }
    fn attempt(&mut self, target: &Isometry3<f64>, seed: Option<&[f64]>) -> Result<IkSolution> {
        match seed {
            Some(s) => self.attempt_from(target, s),
            None => {
                let s = self.default_seed();
                self.attempt_from(target, &s)
            }
        }
    }
}
