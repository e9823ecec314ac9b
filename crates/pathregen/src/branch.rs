//! IK branches: far solves (start waypoint, joint-move targets), the distinct solutions of a
//! pose, and the bounded-deviation search over the start branches (beyond the thesis: its
//! chapter 5 names the unbounded deviation as the method's main setback).
//!
//! The search: where the damped path from the given start exceeds `max_deviation` (or is
//! infeasible), every distinct IK solution of waypoint 0 is tried as the start and the branch
//! is chosen by, in order, feasibility, staying within `max_deviation`, and the largest
//! minimum `W` along the path. What remains infeasible on the chosen branch is reported, never
//! hidden.

use nalgebra::Isometry3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use robocal_ik::{
    IkConfig, IkSolution, IkSolver, IterativeSolver, JointLimitPolicy, LevenbergMarquardt, StepRule,
};
use robocal_kinematics::Robot;

use crate::check::{Regeneration, follow_path_with};
use crate::error::Result;
use crate::params::Params;
use crate::path::Path;

/// Largest joint change per iteration of a far solve, rad: keeps a long solve from
/// overshooting into a joint limit or another branch.
const FAR_MAX_JOINT_STEP: f64 = 0.2;

/// Two solutions closer than this in every joint are the same branch, rad.
const SAME_BRANCH: f64 = 1e-3;

/// The IK configuration of the path's tolerances.
pub(crate) fn ik_config(params: &Params, max_iterations: usize, max_joint_step: f64) -> IkConfig {
    IkConfig {
        max_iterations,
        position_tolerance_m: params.epsilon_position_m,
        rotation_tolerance_rad: params.epsilon_rotation_rad,
        gain: params.gain,
        error_measure: params.error_measure,
        joint_limits: JointLimitPolicy::Clamp,
        max_joint_step,
    }
}

/// A warm-started solve from far away with the path's step rule and a joint-step cap.
pub(crate) fn solve_far<R: StepRule + ?Sized>(
    robot: &Robot,
    rule: &R,
    params: &Params,
    target: &Isometry3<f64>,
    seed: &[f64],
) -> Result<IkSolution> {
    let config = ik_config(params, params.max_iterations_far, FAR_MAX_JOINT_STEP);
    let mut solver = IterativeSolver::new(robot.clone(), rule, config)?;
    Ok(solver.attempt_from(target, seed)?)
}

/// The distinct IK solutions of `target` found from `attempts` seeded random starts (plus the
/// middle of the limits), sorted lexicographically so that the result is deterministic.
///
/// Uses `robocal_ik`'s Levenberg-Marquardt rule (robust from far away) in an
/// [`IterativeSolver`]; a solution counts when it meets the path tolerances.
///
/// # Errors
/// A non-finite target.
pub fn distinct_solutions(
    robot: &Robot,
    target: &Isometry3<f64>,
    params: &Params,
    attempts: usize,
    rng_seed: u64,
) -> Result<Vec<Vec<f64>>> {
    let config = ik_config(params, 300, FAR_MAX_JOINT_STEP);
    let mut solver = IterativeSolver::new(robot.clone(), LevenbergMarquardt::default(), config)?;
    let mut rng = ChaCha8Rng::seed_from_u64(rng_seed);
    let (lo, hi): (Vec<f64>, Vec<f64>) = robot.joints().iter().map(|j| j.sampling_range()).unzip();
    let mut found: Vec<Vec<f64>> = Vec::new();
    let mut seed = solver.default_seed();
    for attempt in 0..attempts.max(1) {
        if attempt > 0 {
            for k in 0..seed.len() {
                seed[k] = rng.random_range(lo[k]..=hi[k]);
            }
        }
        let sol = solver.attempt_from(target, &seed)?;
        if sol.converged
            && !found.iter().any(|f| {
                f.iter()
                    .zip(&sol.q)
                    .all(|(a, b)| (a - b).abs() < SAME_BRANCH)
            })
        {
            found.push(sol.q);
        }
    }
    found.sort_by(|a, b| {
        a.iter()
            .zip(b)
            .map(|(x, y)| x.total_cmp(y))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    Ok(found)
}

/// The distinct solution nearest to `reference` (Euclidean joint distance), if any.
pub(crate) fn nearest_solution(
    robot: &Robot,
    target: &Isometry3<f64>,
    params: &Params,
    reference: &[f64],
) -> Result<Option<Vec<f64>>> {
    let all = distinct_solutions(robot, target, params, 64, 0x5eed)?;
    let dist = |q: &Vec<f64>| -> f64 {
        q.iter()
            .zip(reference)
            .map(|(a, b)| (a - b) * (a - b))
            .sum()
    };
    Ok(all.into_iter().min_by(|a, b| dist(a).total_cmp(&dist(b))))
}

/// One start branch tried by [`regenerate_best_branch`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BranchCandidate {
    /// Start joints of the branch, rad.
    pub start_joints_rad: Vec<f64>,
    /// The path is feasible on this branch.
    pub feasible: bool,
    /// No sample exceeds the allowed deviation.
    pub within_max_deviation: bool,
    /// Smallest manipulability along the path.
    pub min_manipulability: f64,
    /// Largest position deviation, m.
    pub max_position_deviation_m: f64,
    /// Number of infeasible segments.
    pub infeasible_segments: usize,
}

/// The outcome of the branch search.
#[derive(Debug, Clone)]
pub struct BranchSearch {
    /// The regeneration on the chosen branch.
    pub chosen: Regeneration,
    /// Index of the chosen branch in `candidates`.
    pub chosen_index: usize,
    /// Every branch tried (the given start first, when there was one).
    pub candidates: Vec<BranchCandidate>,
    /// Whether the search ran (false when the given start was already good enough).
    pub searched: bool,
}

fn candidate(regen: &Regeneration) -> BranchCandidate {
    let v = regen.verdict();
    BranchCandidate {
        start_joints_rad: regen.start_joints.clone(),
        feasible: v.feasible,
        within_max_deviation: v.within_max_deviation,
        min_manipulability: v.min_manipulability,
        max_position_deviation_m: v.max_position_deviation_m,
        infeasible_segments: v.segments.iter().filter(|s| !s.feasible).count(),
    }
}

/// Follows `path` on the best start branch (see the module docs). With `start = Some(q)` the
/// path is first followed from `q`; only when that is infeasible or exceeds the allowed
/// deviation are the other branches of waypoint 0 tried. With `None` every branch is tried.
/// The branches run in parallel (rayon).
///
/// # Errors
/// As [`follow_path_with`]; [`crate::PathError::NoStartConfiguration`] when no start is given
/// and no branch reaches waypoint 0.
pub fn regenerate_best_branch<R: StepRule + Sync + ?Sized>(
    robot: &Robot,
    path: &Path,
    start: Option<&[f64]>,
    params: &Params,
    rule: &R,
) -> Result<BranchSearch> {
    let mut regens = Vec::new();
    if let Some(q) = start {
        let regen = follow_path_with(robot, path, q, params, rule, &mut |_, _| {})?;
        let c = candidate(&regen);
        if c.feasible && c.within_max_deviation {
            return Ok(BranchSearch {
                chosen: regen,
                chosen_index: 0,
                candidates: vec![c],
                searched: false,
            });
        }
        regens.push(regen);
    }
    let first =
        path.waypoints
            .first()
            .map(|w| w.pose)
            .ok_or_else(|| crate::PathError::EmptyPath {
                source_name: "path".into(),
            })?;
    let starts = distinct_solutions(robot, &first, params, 200, 0xb4a2c4)?;
    if starts.is_empty() && regens.is_empty() {
        let mut solver = IterativeSolver::new(
            robot.clone(),
            LevenbergMarquardt::default(),
            ik_config(params, 300, FAR_MAX_JOINT_STEP),
        )?;
        let best = solver.attempt(&first, None)?;
        return Err(crate::PathError::NoStartConfiguration {
            position_error_m: best.position_error_m,
            rotation_error_rad: best.rotation_error_rad,
        });
    }
    let others: Vec<Result<Regeneration>> = starts
        .par_iter()
        .map(|q| follow_path_with(robot, path, q, params, rule, &mut |_, _| {}))
        .collect();
    for r in others {
        regens.push(r?);
    }
    let candidates: Vec<BranchCandidate> = regens.iter().map(candidate).collect();
    let key = |c: &BranchCandidate| (c.feasible, c.within_max_deviation, c.min_manipulability);
    let mut best = 0;
    for (i, c) in candidates.iter().enumerate() {
        let (bf, bw, bm) = key(&candidates[best]);
        let (f, w, m) = key(c);
        if (f, w) > (bf, bw) || ((f, w) == (bf, bw) && m > bm) {
            best = i;
        }
    }
    let chosen = regens.swap_remove(best);
    Ok(BranchSearch {
        chosen,
        chosen_index: best,
        candidates,
        searched: true,
    })
}
