//! The global solver: random restarts of an [`IterativeSolver`] within a budget (TRAC-IK's
//! idea, without its second SQP thread).

use std::time::{Duration, Instant};

use nalgebra::Isometry3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use robocal_kinematics::Robot;

use crate::branches::Restarts;
use crate::error::{IkError, Result};
use crate::rules::{LevenbergMarquardt, StepRule};
use crate::solution::{IkSolution, Termination};
use crate::solver::{Abandon, AttemptStats, IkConfig, IkSolver, IterativeSolver, JointLimitPolicy};

/// Which converged solution a global solve returns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Selection {
    /// The first one found (fastest).
    #[default]
    First,
    /// Of up to `solutions` converged solutions, the one closest to the seed (Euclidean joint
    /// distance; the middle of the limits when there is no seed).
    ClosestToSeed {
        /// How many solutions to collect before choosing (within the budget).
        solutions: usize,
    },
    /// Of up to `solutions` converged solutions, the one with the largest manipulability.
    MostManipulable {
        /// How many solutions to collect before choosing (within the budget).
        solutions: usize,
    },
}

impl Selection {
    /// How many converged solutions to collect before choosing: 1 for [`Selection::First`].
    fn wanted(self) -> usize {
        match self {
            Selection::First => 1,
            Selection::ClosestToSeed { solutions } | Selection::MostManipulable { solutions } => {
                solutions
            }
        }
    }
}

/// Budget and selection of a global solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlobalConfig {
    /// The local solver's configuration, used for every attempt.
    pub local: IkConfig,
    /// Most attempts (the seeded one included).
    pub max_attempts: usize,
    /// Wall-clock budget per solve; `None` bounds by attempts only (deterministic).
    pub time_budget: Option<Duration>,
    /// Seed of the restart RNG. Each solve restarts the RNG from it, so a solve's result
    /// depends only on its inputs, not on earlier solves.
    pub rng_seed: u64,
    /// Which solution to return.
    pub selection: Selection,
}

impl Default for GlobalConfig {
    fn default() -> Self {
        GlobalConfig {
            local: IkConfig {
                max_iterations: 25,
                joint_limits: JointLimitPolicy::WrapThenClamp,
                ..IkConfig::default()
            },
            max_attempts: 500,
            time_budget: None,
            rng_seed: 0x005e_ed1c_0de2,
            selection: Selection::First,
        }
    }
}

/// Random-restart global solver around any step rule.
///
/// Attempt 0 starts from the seed (when given); every further attempt starts from joints drawn
/// uniformly within the limits (`[-pi, pi]` for an unlimited revolute joint, `[-1, 1]` m for an
/// unlimited prismatic one). The returned solution's `iterations` and `min_manipulability` /
/// `max_damping` cover all attempts.
#[derive(Debug, Clone)]
pub struct GlobalSolver<R> {
    local: IterativeSolver<R>,
    config: GlobalConfig,
    restarts: Restarts,
    start: Vec<f64>,
    chosen: Vec<f64>,
    /// Name override (the default `global` solver).
    label: Option<&'static str>,
}

impl<R: StepRule> GlobalSolver<R> {
    /// A global solver for `robot` around `rule`.
    ///
    /// # Errors
    /// As [`IterativeSolver::new`], and [`IkError::InvalidConfig`] for a zero attempt budget
    /// or a selection asking for zero solutions.
    pub fn new(robot: Robot, rule: R, config: GlobalConfig) -> Result<Self> {
        if config.max_attempts == 0 {
            return Err(IkError::InvalidConfig {
                field: "max_attempts".into(),
                reason: "must be at least 1".into(),
            });
        }
        if matches!(
            config.selection,
            Selection::ClosestToSeed { solutions: 0 } | Selection::MostManipulable { solutions: 0 }
        ) {
            return Err(IkError::InvalidConfig {
                field: "selection.solutions".into(),
                reason: "must be at least 1".into(),
            });
        }
        let restarts = Restarts::new(&robot);
        let n = robot.n_joints();
        let local = IterativeSolver::new(robot, rule, config.local)?;
        Ok(GlobalSolver {
            local,
            config,
            restarts,
            start: vec![0.0; n],
            chosen: vec![0.0; n],
            label: None,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &GlobalConfig {
        &self.config
    }

    /// The local solver driven by the restarts.
    pub fn local(&self) -> &IterativeSolver<R> {
        &self.local
    }
}

impl GlobalSolver<LevenbergMarquardt> {
    /// The default `global` solver: [`LevenbergMarquardt`] with `lambda = 0.1`, `w_N = 1e-7`
    /// (see [`LevenbergMarquardt::with_error_scale`]), and early abandonment of attempts that
    /// do not halve their error score within 5 iterations (TRAC-IK's idea: a restart from a
    /// fresh random seed is cheaper than a slow attempt). Reports its name as `global`.
    ///
    /// # Errors
    /// As [`GlobalSolver::new`].
    pub fn default_global(robot: Robot, config: GlobalConfig) -> Result<Self> {
        let rule =
            LevenbergMarquardt::new(1e-7, nalgebra::Vector6::repeat(1.0)).with_error_scale(0.1);
        let mut solver = GlobalSolver::new(robot, rule, config)?;
        solver.local.abandon = Some(Abandon {
            window: 5,
            ratio: 0.5,
        });
        solver.label = Some("global");
        Ok(solver)
    }
}

impl<R: StepRule> GlobalSolver<R> {
    /// The start of attempt `attempts` into `self.start`: the seed for the first attempt
    /// when there is one, else joints drawn within the limits (the RNG seeded on first use).
    #[inline]
    fn draw_start(&mut self, attempts: usize, seed: Option<&[f64]>, rng: &mut Option<ChaCha8Rng>) {
        match (attempts, seed) {
            (0, Some(s)) => self.start.copy_from_slice(s),
            _ => {
                let rng =
                    rng.get_or_insert_with(|| ChaCha8Rng::seed_from_u64(self.config.rng_seed));
                self.restarts.draw(rng, &mut self.start);
            }
        }
    }

    /// Weighs the attempt just run (its joints in `self.local.best`) against the choice so
    /// far: a converged one by the selection's value (smaller is better: 0 for the first,
    /// the squared distance to `reference`, minus `W`), a non-converged one, while none has
    /// converged, by its error score; the chosen joints go to `self.chosen`. Returns the
    /// number of converged attempts.
    #[inline]
    fn consider(&mut self, choice: &mut Choice, stats: AttemptStats, reference: &[f64]) -> usize {
        if stats.converged {
            choice.found += 1;
            let value = match self.config.selection {
                Selection::First => 0.0,
                Selection::ClosestToSeed { .. } => self
                    .local
                    .best
                    .iter()
                    .zip(reference)
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>(),
                Selection::MostManipulable { .. } => -IkSolver::robot(&self.local)
                    .yoshikawa(&self.local.best)
                    .unwrap_or(0.0),
            };
            if choice.best_stats.is_none_or(|b: AttemptStats| !b.converged)
                || value < choice.best_value
            {
                choice.best_value = value;
                choice.best_stats = Some(stats);
                self.chosen.copy_from_slice(&self.local.best);
            }
        } else if choice.found == 0 {
            let tol = self.config.local;
            let score = (stats.position_error_m / tol.position_tolerance_m)
                .max(stats.rotation_error_rad / tol.rotation_tolerance_rad);
            // `best_stats.is_none()`: a target so far away that every score overflows to
            // infinity still gets its (non-converged) best attempt reported.
            if score < choice.fallback_score || choice.best_stats.is_none() {
                choice.fallback_score = score;
                choice.best_stats = Some(stats);
                self.chosen.copy_from_slice(&self.local.best);
            }
        }
        choice.found
    }
}

/// The solution a global solve has chosen so far.
struct Choice {
    /// Converged attempts so far.
    found: usize,
    /// The selection value of the chosen converged attempt (smaller is better).
    best_value: f64,
    /// The chosen attempt's statistics.
    best_stats: Option<AttemptStats>,
    /// The error score of the chosen attempt while none has converged.
    fallback_score: f64,
}

impl<R: StepRule> IkSolver for GlobalSolver<R> {
    fn name(&self) -> String {
        match self.label {
            Some(label) => label.to_string(),
            None => format!("global-{}", self.local.rule().name()),
        }
    }

    fn robot(&self) -> &Robot {
        IkSolver::robot(&self.local)
    }

    fn attempt(&mut self, target: &Isometry3<f64>, seed: Option<&[f64]>) -> Result<IkSolution> {
        let target = IterativeSolver::<R>::check_target(target)?;
        if let Some(s) = seed {
            self.local.check_seed(s)?;
        }
        let t0 = self.config.time_budget.map(|_| Instant::now());
        // Seeded on the first restart only: a solve that converges from its seed never pays
        // for the ChaCha key setup.
        let mut rng: Option<ChaCha8Rng> = None;
        let wanted = self.config.selection.wanted();
        // Only the closest-to-seed selection needs a reference; borrow the seed when there
        // is one.
        let default_reference;
        let reference: &[f64] = match (seed, self.config.selection) {
            (Some(s), _) => s,
            (None, Selection::ClosestToSeed { .. }) => {
                default_reference = self.local.default_seed();
                &default_reference
            }
            (None, _) => &[],
        };
        let mut choice = Choice {
            found: 0,
            best_value: f64::INFINITY,
            best_stats: None,
            fallback_score: f64::INFINITY,
        };
        let mut iterations = 0;
        let mut min_w = f64::INFINITY;
        let mut max_mu = 0.0_f64;
        let mut attempts = 0;
        let mut termination = Termination::AttemptBudget;
        while attempts < self.config.max_attempts {
            if let (Some(t0), Some(budget)) = (t0, self.config.time_budget)
                && attempts > 0
                && t0.elapsed() >= budget
            {
                termination = Termination::TimeBudget;
                break;
            }
            self.draw_start(attempts, seed, &mut rng);
            attempts += 1;
            let start = std::mem::take(&mut self.start);
            let stats = self.local.run(&target, &start);
            self.start = start;
            iterations += stats.iterations;
            min_w = min_w.min(stats.min_manipulability);
            max_mu = max_mu.max(stats.max_damping);
            if self.consider(&mut choice, stats, reference) >= wanted {
                termination = Termination::Converged;
                break;
            }
        }
        let best_stats = choice.best_stats;
        let Some(stats) = best_stats else {
            // Unreachable with max_attempts >= 1, but never panic: report the seed.
            return Err(IkError::InvalidConfig {
                field: "max_attempts".into(),
                reason: "no attempt was made".into(),
            });
        };
        Ok(IkSolution {
            q: self.chosen.clone(),
            converged: stats.converged,
            iterations,
            restarts: attempts - 1,
            position_error_m: stats.position_error_m,
            rotation_error_rad: stats.rotation_error_rad,
            min_manipulability: min_w,
            max_damping: max_mu,
            termination: if stats.converged {
                Termination::Converged
            } else {
                termination
            },
        })
    }
}
