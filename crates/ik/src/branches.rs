//! Branch enumeration: the distinct IK solutions of one pose, from seeded random restarts.
//!
//! A 6-joint arm reaches a regular pose in up to 16 configurations (shoulder, elbow and wrist
//! flips, and turns of joints with more than a full turn of range). Which one a path starts on
//! decides whether the path is feasible, so a path checker wants all of them, not the first.
//! [`IterativeSolver::distinct_solutions`] runs one attempt from the middle of the limits and
//! `attempts - 1` from joints drawn uniformly within the limits (a ChaCha8 generator seeded
//! with `rng_seed`: the same inputs give the same list), keeps the converged ones, merges the
//! ones within [`SAME_BRANCH_RAD`] of each other in every joint, and sorts the list
//! lexicographically.

use nalgebra::Isometry3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robocal_kinematics::Robot;

use crate::error::Result;
use crate::rules::StepRule;
use crate::solver::IterativeSolver;

/// Two solutions closer than this in every joint are the same branch, rad (m for a prismatic
/// joint).
pub const SAME_BRANCH_RAD: f64 = 1e-3;

/// Uniform restart seeds within each joint's sampling range (its limits, or `[-pi, pi]` /
/// `[-1, 1]` m where a joint is unlimited). Shared by the global solver and the branch
/// enumeration.
#[derive(Debug, Clone)]
pub(crate) struct Restarts {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Restarts {
    pub(crate) fn new(robot: &Robot) -> Self {
        let (lo, hi) = robot.joints().iter().map(|j| j.sampling_range()).unzip();
        Restarts { lo, hi }
    }

    /// Fills `q` with one uniform draw.
    #[inline]
    pub(crate) fn draw(&self, rng: &mut ChaCha8Rng, q: &mut [f64]) {
        for (k, v) in q.iter_mut().enumerate() {
            *v = rng.random_range(self.lo[k]..=self.hi[k]);
        }
    }
}

fn lexicographic(a: &[f64], b: &[f64]) -> std::cmp::Ordering {
    a.iter()
        .zip(b)
        .map(|(x, y)| x.total_cmp(y))
        .find(|o| o.is_ne())
        .unwrap_or(std::cmp::Ordering::Equal)
}

impl<R: StepRule> IterativeSolver<R> {
    /// The distinct solutions of `target` found by `attempts` attempts (at least one) with
    /// this solver's configuration (see the module docs), sorted lexicographically. A
    /// solution counts when it meets the configuration's tolerances.
    ///
    /// # Errors
    /// [`crate::IkError::NonFinite`] for a target with a NaN or infinite number.
    pub fn distinct_solutions(
        &mut self,
        target: &Isometry3<f64>,
        attempts: usize,
        rng_seed: u64,
    ) -> Result<Vec<Vec<f64>>> {
        let target = Self::check_target(target)?;
        let restarts = Restarts::new(crate::IkSolver::robot(self));
        let mut rng = ChaCha8Rng::seed_from_u64(rng_seed);
        let mut found: Vec<Vec<f64>> = Vec::new();
        let mut seed = self.default_seed();
        for attempt in 0..attempts.max(1) {
            if attempt > 0 {
                restarts.draw(&mut rng, &mut seed);
            }
            let stats = self.run(&target, &seed);
            if stats.converged
                && !found.iter().any(|f| {
                    f.iter()
                        .zip(&self.best)
                        .all(|(a, b)| (a - b).abs() < SAME_BRANCH_RAD)
                })
            {
                found.push(self.best.clone());
            }
        }
        found.sort_by(|a, b| lexicographic(a, b));
        Ok(found)
    }

    /// Of [`IterativeSolver::distinct_solutions`], the one nearest to `reference` (Euclidean
    /// joint distance), if any.
    ///
    /// # Errors
    /// As [`IterativeSolver::distinct_solutions`], and [`crate::IkError::SeedLength`] for a
    /// reference of the wrong length.
    pub fn nearest_solution(
        &mut self,
        target: &Isometry3<f64>,
        reference: &[f64],
        attempts: usize,
        rng_seed: u64,
    ) -> Result<Option<Vec<f64>>> {
        let n = crate::IkSolver::robot(self).n_joints();
        if reference.len() != n {
            return Err(crate::IkError::SeedLength {
                expected: n,
                got: reference.len(),
            });
        }
        let all = self.distinct_solutions(target, attempts, rng_seed)?;
        let dist = |q: &Vec<f64>| -> f64 {
            q.iter()
                .zip(reference)
                .map(|(a, b)| (a - b) * (a - b))
                .sum()
        };
        Ok(all.into_iter().min_by(|a, b| dist(a).total_cmp(&dist(b))))
    }
}
