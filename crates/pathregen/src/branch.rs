//! IK branches: far solves (start waypoint, joint-move targets), the distinct solutions of a
//! pose, and the bounded-deviation search over the start branches (beyond the thesis: its
//! chapter 5 names the unbounded deviation as the method's main setback).
//!
//! The search: where the damped path from the given start exceeds `max_deviation` (or is
//! infeasible), every distinct IK solution of waypoint 0 is tried as the start and the branch
//! is chosen by, in order, feasibility, staying within `max_deviation`, and then the start
//! nearest to the given start joints (largest joint difference), or without given joints the
//! largest minimum `W` along the path. What remains infeasible on the chosen branch is reported, never
//! hidden.

use nalgebra::Isometry3;
use rayon::prelude::*;
use robocal_ik::{IkConfig, IkSolver, IterativeSolver, JointLimitPolicy, LevenbergMarquardt};
use robocal_kinematics::Robot;
use robocal_progress::{NoProgress, Progress};

use crate::check::{Regeneration, follow_path_with};
use crate::error::Result;
use crate::params::Params;
use crate::path::Path;

/// Largest joint change per iteration of a far solve, rad: keeps a long solve from
/// overshooting into a joint limit or another branch.
pub(crate) const FAR_MAX_JOINT_STEP: f64 = 0.2;

/// The IK configuration of the path's tolerances.
pub(crate) fn ik_config(params: &Params, max_iterations: usize, max_joint_step: f64) -> IkConfig {
    IkConfig {
        max_iterations,
        position_tolerance_m: params.position_tolerance_m,
        rotation_tolerance_rad: params.rotation_tolerance_rad,
        gain: params.gain,
        error_measure: params.error_measure,
        joint_limits: JointLimitPolicy::Clamp,
        max_joint_step,
    }
}

/// The solver of the branch enumeration: `robocal_ik`'s Levenberg-Marquardt rule (robust from
/// far away) with the path's tolerances, 300 iterations and the far-solve joint-step cap.
pub(crate) fn branch_solver(
    robot: &Robot,
    params: &Params,
) -> Result<IterativeSolver<LevenbergMarquardt>> {
    Ok(IterativeSolver::new(
        robot.clone(),
        LevenbergMarquardt::default(),
        ik_config(params, 300, FAR_MAX_JOINT_STEP),
    )?)
}

/// The distinct IK solutions of `target` within the path tolerances, from `attempts` seeded
/// random starts (plus the middle of the limits), sorted lexicographically: the branch
/// enumeration of `robocal_ik` ([`IterativeSolver::distinct_solutions`]) with
/// `branch_solver`'s configuration.
///
/// # Errors
/// A non-finite target, invalid parameters.
pub fn distinct_solutions(
    robot: &Robot,
    target: &Isometry3<f64>,
    params: &Params,
    attempts: usize,
    rng_seed: u64,
) -> Result<Vec<Vec<f64>>> {
    params.validate()?;
    if crate::check::beyond_reach(robot, target) {
        // No configuration reaches it: no restarts.
        return Ok(Vec::new());
    }
    Ok(branch_solver(robot, params)?.distinct_solutions(target, attempts, rng_seed)?)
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
    /// The branch was followed only up to this waypoint (its first infeasible segment ends
    /// there) because another branch is feasible, which ranks first whatever the rest of
    /// this one does; the other figures are of the path up to there. Absent when the branch
    /// was followed to the end.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stopped_at_waypoint: Option<usize>,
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
        stopped_at_waypoint: None,
    }
}

/// Follows `path` on the best start branch (see the module docs). With `start = Some(q)` the
/// path is first followed from `q`; only when that is infeasible or exceeds the allowed
/// deviation are the other branches of waypoint 0 tried. With `None` every branch is tried.
/// The branches run in parallel (rayon); each is followed first only to its first infeasible
/// segment, and to the end only when no branch is feasible (see
/// [`BranchCandidate::stopped_at_waypoint`]).
///
/// # Errors
/// As [`follow_path_with`]; [`crate::PathError::NoStartConfiguration`] when no start is given
/// and no branch reaches waypoint 0.
pub fn regenerate_best_branch(
    robot: &Robot,
    path: &Path,
    start: Option<&[f64]>,
    params: &Params,
) -> Result<BranchSearch> {
    regenerate_best_branch_with(robot, path, start, params, &NoProgress)
}

/// [`regenerate_best_branch`] reporting to `progress`: one step "branch search" whose units
/// are the start branches followed (advanced once per finished branch, from the worker
/// threads; nothing is reported per sample), and a step "branch search (to the end)" when no
/// branch is feasible and the branches stopped at their first infeasible segment are
/// followed to the end.
///
/// # Errors
/// As [`regenerate_best_branch`].
pub fn regenerate_best_branch_with(
    robot: &Robot,
    path: &Path,
    start: Option<&[f64]>,
    params: &Params,
    progress: &dyn Progress,
) -> Result<BranchSearch> {
    let mut regens = Vec::new();
    if let Some(q) = start {
        let regen = follow_path_with(robot, path, q, params, &mut |_, _| {})?;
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
    let starts = branch_starts(robot, path, params, regens.is_empty())?;
    // Phase 1: every branch is followed up to its first infeasible segment. A branch that
    // gets to the end is feasible, and a feasible branch ranks above every infeasible one
    // (`best_candidate`), so when one exists the stopped branches can never be chosen and
    // their rest is not followed: a branch that loses the path (a reach test with restarts
    // at every waypoint of the lost stretch) costs only its feasible prefix. Phase 2, only
    // when no branch is feasible: the stopped branches are followed to the end, as the
    // ranking among infeasible branches needs their whole path.
    let offset = regens.len();
    let mut given: Option<usize> = None;
    let mut candidates: Vec<Option<BranchCandidate>> = vec![None; offset + starts.len()];
    // Only the candidates are kept while branches are compared; the chosen branch is followed
    // again at the end (see `search`).
    if let Some(regen) = regens.pop() {
        candidates[0] = Some(candidate(&regen));
        given = Some(0);
    }
    let phase1: Vec<(usize, &Vec<f64>)> = starts
        .iter()
        .enumerate()
        .map(|(k, q)| (offset + k, q))
        .collect();
    progress.begin("branch search", starts.len() as u64);
    let (mut candidates, mut best, stopped) = search(
        robot, path, params, start, &phase1, candidates, None, true, progress,
    )?;
    progress.finish();
    if best.is_none() && !stopped.is_empty() {
        let phase2: Vec<(usize, &Vec<f64>)> =
            stopped.iter().map(|&i| (i, &starts[i - offset])).collect();
        progress.begin("branch search (to the end)", phase2.len() as u64);
        let (c, b, _) = search(
            robot, path, params, start, &phase2, candidates, given, false, progress,
        )?;
        progress.finish();
        candidates = c;
        best = b;
    } else if best.is_none() {
        best = given;
    }
    let candidates: Vec<BranchCandidate> = candidates.into_iter().flatten().collect();
    // Not reached: there was a given start or at least one branch, and no error.
    let Some(chosen_index) = best else {
        return Err(crate::PathError::EmptyPath {
            source_name: "path".into(),
        });
    };
    debug_assert_eq!(chosen_index, best_candidate(&candidates, start));
    // Following is deterministic: the chosen branch followed again is the regeneration that
    // was compared (a chosen branch of the first phase reached the end without stopping).
    let chosen_start = match chosen_index.checked_sub(offset) {
        Some(k) => &starts[k],
        None => start.ok_or_else(|| crate::PathError::EmptyPath {
            source_name: "path".into(),
        })?,
    };
    let chosen = follow_path_with(robot, path, chosen_start, params, &mut |_, _| {})?;
    Ok(BranchSearch {
        chosen,
        chosen_index,
        candidates,
        searched: true,
    })
}

/// The distinct IK branches of the first waypoint of `path` (seeded restarts); when there are
/// none and no start was given (`no_given`), an error with the best attempt's errors.
fn branch_starts(
    robot: &Robot,
    path: &Path,
    params: &Params,
    no_given: bool,
) -> Result<Vec<Vec<f64>>> {
    let first =
        path.waypoints
            .first()
            .map(|w| w.pose)
            .ok_or_else(|| crate::PathError::EmptyPath {
                source_name: "path".into(),
            })?;
    let starts = distinct_solutions(robot, &first, params, 200, 0xb4a2c4)?;
    if starts.is_empty() && no_given {
        let mut solver = branch_solver(robot, params)?;
        let best = solver.attempt(&first, None)?;
        return Err(crate::PathError::NoStartConfiguration {
            position_error_m: best.position_error_m,
            rotation_error_rad: best.rotation_error_rad,
        });
    }
    Ok(starts)
}

/// The candidates, the index of the best branch and the branches stopped short.
type Searched = (Vec<Option<BranchCandidate>>, Option<usize>, Vec<usize>);

/// Follows the branches `(index, start joints)` in parallel, filling `candidates[index]`,
/// and keeps only the index of the best branch so far (starting from `best`): each finished
/// branch is compared with it as it ends (on any worker) and its regeneration is dropped, so
/// memory holds at most one regeneration per worker thread; the caller follows the chosen
/// branch again. The choice is the same as comparing all
/// of them in index order (`best_candidate`): a branch replaces the best only when it is
/// strictly better, an equal one only when its index is lower. With `stop_at_infeasible` a
/// branch stops at its first infeasible segment, is not kept and is listed as stopped. The
/// error of the lowest index wins.
#[allow(clippy::too_many_arguments)]
fn search(
    robot: &Robot,
    path: &Path,
    params: &Params,
    start: Option<&[f64]>,
    branches: &[(usize, &Vec<f64>)],
    candidates: Vec<Option<BranchCandidate>>,
    best: Option<usize>,
    stop_at_infeasible: bool,
    progress: &dyn Progress,
) -> Result<Searched> {
    let state = std::sync::Mutex::new((
        candidates,
        best,
        Vec::new(),
        None::<(usize, crate::PathError)>,
    ));
    branches.par_iter().for_each(|&(index, q)| {
        let r = crate::check::follow(robot, path, q, params, &mut |_, _| {}, stop_at_infeasible)
            // Only the candidate is kept: the regeneration (every sample) goes here, before
            // the next branch on this worker records its own.
            .map(|(regen, stopped)| (candidate(&regen), stopped));
        progress.advance(1);
        // A panic in a worker is resumed on the caller by rayon; the data stays usable.
        let mut guard = state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let (candidates, best, stopped, error) = &mut *guard;
        match r {
            Err(e) => {
                if error.as_ref().is_none_or(|(i, _)| index < *i) {
                    *error = Some((index, e));
                }
            }
            Ok((mut c, Some(waypoint))) => {
                c.stopped_at_waypoint = Some(waypoint);
                candidates[index] = Some(c);
                stopped.push(index);
            }
            Ok((c, None)) => {
                let replace = match best {
                    None => true,
                    Some(b) => match candidates[*b].as_ref() {
                        Some(bc) => better(&c, bc, start) || (index < *b && !better(bc, &c, start)),
                        None => true,
                    },
                };
                candidates[index] = Some(c);
                if replace {
                    *best = Some(index);
                }
            }
        }
    });
    let (candidates, best, mut stopped, error) = state
        .into_inner()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some((_, e)) = error {
        return Err(e);
    }
    stopped.sort_unstable();
    Ok((candidates, best, stopped))
}

/// The largest joint difference between `a` and `b`, rad.
fn joint_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The index of the best candidate: feasible before infeasible, within the deviation bound
/// before beyond it; among equals, the start nearest to `given` (largest joint difference)
/// when start joints were given, the largest smallest manipulability otherwise.
fn best_candidate(candidates: &[BranchCandidate], given: Option<&[f64]>) -> usize {
    let mut best = 0;
    for (i, c) in candidates.iter().enumerate().skip(1) {
        if better(c, &candidates[best], given) {
            best = i;
        }
    }
    best
}

/// Whether candidate `c` is strictly better than `b` (see [`best_candidate`]).
fn better(c: &BranchCandidate, b: &BranchCandidate, given: Option<&[f64]>) -> bool {
    let (ck, bk) = (
        (c.feasible, c.within_max_deviation),
        (b.feasible, b.within_max_deviation),
    );
    match ck.cmp(&bk) {
        std::cmp::Ordering::Greater => true,
        std::cmp::Ordering::Less => false,
        std::cmp::Ordering::Equal => match given {
            Some(q) => {
                joint_distance(&c.start_joints_rad, q) < joint_distance(&b.start_joints_rad, q)
            }
            None => c.min_manipulability > b.min_manipulability,
        },
    }
}

#[cfg(test)]
mod selection_tests {
    use super::*;

    fn cand(q: f64, feasible: bool, within: bool, w: f64) -> BranchCandidate {
        BranchCandidate {
            start_joints_rad: vec![q, 0.0],
            feasible,
            within_max_deviation: within,
            min_manipulability: w,
            max_position_deviation_m: 0.0,
            infeasible_segments: 0,
            stopped_at_waypoint: None,
        }
    }

    #[test]
    fn nearest_branch_wins_among_equals_when_start_given() {
        let c = [
            cand(3.0, true, true, 0.9),
            cand(0.2, true, true, 0.1),
            cand(0.1, false, false, 0.5),
        ];
        assert_eq!(best_candidate(&c, Some(&[0.0, 0.0])), 1);
        assert_eq!(best_candidate(&c, None), 0);
    }

    #[test]
    fn within_bound_beats_nearer_beyond_bound() {
        let c = [cand(0.0, false, false, 0.5), cand(2.0, false, true, 0.1)];
        assert_eq!(best_candidate(&c, Some(&[0.0, 0.0])), 1);
    }
}
