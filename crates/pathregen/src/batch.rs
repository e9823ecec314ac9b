//! Many paths (or many cells) at once, in parallel with rayon.

use rayon::prelude::*;
use robocal_kinematics::Robot;

use crate::check::{Regeneration, follow_path};
use crate::error::Result;
use crate::params::Params;
use crate::path::Path;

/// One path to follow: the robot (with its tool and base, i.e. one cell), the path in the
/// robot's world frame, the start joints and the parameters.
#[derive(Debug, Clone, Copy)]
pub struct BatchJob<'a> {
    /// The robot of the cell.
    pub robot: &'a Robot,
    /// The path, in the robot's world frame.
    pub path: &'a Path,
    /// Start joints, SI.
    pub start: &'a [f64],
    /// Parameters.
    pub params: &'a Params,
}

/// Follows every job with its parameters' step rule ([`Params::rule`]), in parallel on rayon's
/// global pool; results are in job order. Each job is independent, so the speed-up is
/// near-linear in the cores.
pub fn follow_batch(jobs: &[BatchJob<'_>]) -> Vec<Result<Regeneration>> {
    jobs.par_iter()
        .map(|j| follow_path(j.robot, j.path, j.start, j.params))
        .collect()
}
