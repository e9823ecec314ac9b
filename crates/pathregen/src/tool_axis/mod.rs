//! Regeneration with a free tool axis: for a tool symmetric about its z axis (a glue nozzle,
//! a welding torch, a deburring spindle), the rotation `psi` about the tool's z axis is
//! searched along the path to keep the arm away from singularities, joint limits and
//! unreachable poses. Beyond the thesis (its chapter 5 lists bounded deviation as future
//! work).
//!
//! # What is searched
//!
//! Every pose of the path becomes `pose * Rz(psi)`: the position and the direction of the
//! tool's z axis stay as programmed, only the turn about that axis changes. `psi` is a
//! function of the path length `s`, and it is bounded:
//!
//! - `|psi| <= max_angle_rad` everywhere (default 180 deg);
//! - `|psi(s2) - psi(s1)| <= max_rate_rad_per_m * (s2 - s1)` (default 0.5 deg per mm of
//!   path). A move without length (a pure reorientation) keeps `psi`; the bound applies to
//!   joint moves too, over the straight line between their ends.
//!
//! The path is cut into *knots*: the waypoints, and points every `knot_spacing_m` (default
//! 10 mm) along each linear move. At every knot, the candidate angles are a grid of step
//! `grid_step_rad` (default 5 deg) over `[-max_angle, max_angle]`. Each candidate of each
//! knot is scored with one warm-started Levenberg-Marquardt solve (the joints of the same
//! candidate at the previous knot as seed, so a candidate is a continuous family along the
//! path): not reached is *bad*; reached scores
//! `min(W / W0, distance_to_limits / 10 deg, 2)` (saturated: beyond twice the damping
//! threshold and 20 deg from every limit, all candidates are equally good). A dynamic
//! programme over the knots then picks one candidate per knot, with the rate bound as the
//! transition constraint (and, along a linear move, a joint change between knots of at most
//! `max_joint_step_rad` per follower sample, so a flip between branches is never a
//! transition), minimising, in this order: the bad knots and transitions, then maximising
//! the smallest score along the path, then minimising the rotation (`sum |psi|` plus
//! `sum |delta psi|`, in grid steps). The profile is deterministic: ties go to the smaller
//! angle index.
//!
//! The chosen profile is interpolated linearly between knots, sampled at the follower's
//! steps (the orientation step also counts the turn of `psi`, so every sample is within
//! `step_length_m` and `step_angle_rad` of the previous), and followed by the real path
//! follower ([`crate::follow_path_with`]) from the same start joints: what is reported is
//! always a complete follow, never the search's estimate. The rotated path is taken when its
//! verdict is better than the path as programmed (feasible before infeasible, within the
//! allowed deviation before beyond it, then fewer samples with a reason); otherwise the path
//! is kept as programmed and the outcome says so.
//!
//! A path that is feasible as programmed and within the allowed deviation, every rotation
//! counted, is never changed: the search does not run and `psi = 0` everywhere. Otherwise
//! the rotated path is compared with the path as programmed, both measured with the free
//! axis; on a tie the one closer to its own plan wins (a path as programmed may pass the
//! free-axis measure only because a joint clamped at its limit turned the tool about its
//! axis, unplanned). Each segment reports the largest rotation between the planned and the
//! reached pose, so such a turn is never hidden.
//!
//! # Deviation with a free axis
//!
//! For a tool-axis-free path, [`measure_tool_axis_free`] replaces each sample's rotation
//! deviation by the angle between the desired and the achieved tool z axes, and counts a
//! sample as within tolerance when its position and that angle are within the tolerances:
//! a turn about the tool axis is not a deviation. Paths whose tool axis is not free are
//! never measured this way.
//!
//! # Bounds
//!
//! At most [`MAX_TOOL_AXIS_KNOTS`] knots, [`MAX_TOOL_AXIS_CANDIDATES`] candidates per knot,
//! [`MAX_TOOL_AXIS_NODES`] scored candidates in all (one IK solve each), and
//! [`MAX_TOOL_AXIS_SAMPLES`] samples in the rotated path. A path beyond them is not searched
//! (outcome [`ToolAxisOutcome::TooLarge`], the path kept as programmed, and the reason names
//! the count); a grid beyond them is a parameter error. The candidates are scored in
//! parallel (rayon), one column of candidates per task; the result does not depend on the
//! thread count.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rayon::prelude::*;
use robocal_ik::{IterativeSolver, LevenbergMarquardt};
use robocal_kinematics::Robot;
use robocal_progress::{NoProgress, Progress};

use crate::branch::{FAR_MAX_JOINT_STEP, ik_config};
use crate::check::{Regeneration, follow_path_with};
use crate::error::{PathError, Result};
use crate::params::Params;
use crate::path::{MoveType, Path};
use crate::sampling::LinearMove;
use crate::verdict::sample_reasons;

mod dense;
mod profile;

use dense::{remap, rotated_path, segment_rotations};
use profile::best_profile;

/// The most knots (waypoints plus intermediate points) a search uses.
pub const MAX_TOOL_AXIS_KNOTS: usize = 2000;
/// The most candidate angles per knot (a 1 deg grid over +-180 deg).
pub const MAX_TOOL_AXIS_CANDIDATES: usize = 361;
/// The most candidates scored in all (knots times candidates; one IK solve each).
pub const MAX_TOOL_AXIS_NODES: usize = 200_000;
/// The most samples of the rotated path followed for the verification.
pub const MAX_TOOL_AXIS_SAMPLES: usize = 1_000_000;

/// Distance to a joint limit at which a candidate scores 1, rad (10 deg).
const LIMIT_MARGIN_RAD: f64 = 0.174_532_925_199_432_95;
/// A candidate's score saturates here (see the module docs).
const SCORE_CAP: f64 = 2.0;
/// Iterations of one candidate's solve from its neighbour.
const KNOT_ITERATIONS: usize = 100;

/// Bounds and resolution of the tool-axis search, SI.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ToolAxisParams {
    /// Largest change of the rotation about the tool axis per metre of path, rad/m
    /// (default 0.5 deg/mm = 8.73 rad/m). 0 allows one constant rotation for the whole path.
    pub max_rate_rad_per_m: f64,
    /// Largest rotation about the tool axis, either way, rad (default pi: 180 deg).
    pub max_angle_rad: f64,
    /// Step of the candidate angles, rad (default 5 deg).
    pub grid_step_rad: f64,
    /// Largest distance between knots along a linear move, m (default 10 mm).
    pub knot_spacing_m: f64,
}

impl Default for ToolAxisParams {
    fn default() -> Self {
        ToolAxisParams {
            max_rate_rad_per_m: 0.5_f64.to_radians() * 1e3,
            max_angle_rad: std::f64::consts::PI,
            grid_step_rad: 5.0_f64.to_radians(),
            knot_spacing_m: 0.01,
        }
    }
}

fn invalid(name: &'static str, reason: String) -> PathError {
    PathError::InvalidParameter { name, reason }
}

impl ToolAxisParams {
    /// Checks every parameter.
    ///
    /// # Errors
    /// [`PathError::InvalidParameter`] naming the first parameter out of its domain: a
    /// negative or non-finite rate, an angle bound outside `(0, 180] deg`, a grid step that is
    /// not positive or gives more than [`MAX_TOOL_AXIS_CANDIDATES`] candidates, a knot spacing
    /// that is not positive.
    pub fn validate(&self) -> Result<()> {
        if !(self.max_rate_rad_per_m.is_finite() && self.max_rate_rad_per_m >= 0.0) {
            return Err(invalid(
                "max_rate_rad_per_m",
                format!(
                    "the rate of the rotation about the tool axis must be >= 0 and finite, got {} deg/mm",
                    self.max_rate_rad_per_m.to_degrees() * 1e-3
                ),
            ));
        }
        if !(self.max_angle_rad.is_finite()
            && self.max_angle_rad > 0.0
            && self.max_angle_rad <= std::f64::consts::PI * (1.0 + 1e-12))
        {
            return Err(invalid(
                "max_angle_rad",
                format!(
                    "must be in (0, 180] deg, got {} deg",
                    self.max_angle_rad.to_degrees()
                ),
            ));
        }
        if !(self.grid_step_rad.is_finite() && self.grid_step_rad > 0.0) {
            return Err(invalid(
                "grid_step_rad",
                format!(
                    "must be positive and finite, got {} deg",
                    self.grid_step_rad.to_degrees()
                ),
            ));
        }
        let n = self.candidate_count();
        if n > MAX_TOOL_AXIS_CANDIDATES {
            return Err(invalid(
                "grid_step_rad",
                format!(
                    "a step of {} deg over +-{} deg gives {n} candidates per knot; at most {MAX_TOOL_AXIS_CANDIDATES}",
                    self.grid_step_rad.to_degrees(),
                    self.max_angle_rad.to_degrees()
                ),
            ));
        }
        if !(self.knot_spacing_m.is_finite() && self.knot_spacing_m > 0.0) {
            return Err(invalid(
                "knot_spacing_m",
                format!(
                    "must be positive and finite, got {} mm",
                    self.knot_spacing_m * 1e3
                ),
            ));
        }
        Ok(())
    }

    /// Candidates on each side of 0.
    fn half_count(&self) -> usize {
        let h = (self.max_angle_rad / self.grid_step_rad + 1e-9).floor();
        if h.is_finite() {
            h.min(1e6) as usize
        } else {
            usize::MAX / 4
        }
    }

    /// Candidate angles per knot (`2 h + 1`).
    pub fn candidate_count(&self) -> usize {
        self.half_count().saturating_mul(2).saturating_add(1)
    }
}

/// What the tool-axis search did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ToolAxisOutcome {
    /// The tool axis is not free: nothing was searched.
    NotFree,
    /// The path is feasible as programmed and within the allowed deviation: kept unchanged.
    FeasibleAsProgrammed,
    /// The path was rotated about the tool axis (the profile is in the segments).
    Rotated,
    /// Searched, but the best profile was not better than the path as programmed: kept.
    NoImprovement,
    /// The path exceeds the search's bounds (see the module docs): kept, not searched.
    TooLarge,
}

impl ToolAxisOutcome {
    /// As written in `report.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            ToolAxisOutcome::NotFree => "not-free",
            ToolAxisOutcome::FeasibleAsProgrammed => "feasible-as-programmed",
            ToolAxisOutcome::Rotated => "rotated",
            ToolAxisOutcome::NoImprovement => "no-improvement",
            ToolAxisOutcome::TooLarge => "too-large",
        }
    }
}

/// The rotation about the tool axis used along one segment (`from -> to`, 0-based
/// waypoints), rad; all zero when the path was not rotated.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SegmentRotation {
    /// Start waypoint.
    pub from: usize,
    /// End waypoint.
    pub to: usize,
    /// Rotation at the start waypoint, rad.
    pub start_rad: f64,
    /// Rotation at the end waypoint, rad.
    pub end_rad: f64,
    /// Smallest rotation along the segment, rad.
    pub min_rad: f64,
    /// Largest rotation along the segment, rad.
    pub max_rad: f64,
    /// Largest rate of change along the segment, rad per metre of path.
    pub max_rate_rad_per_m: f64,
    /// Largest rotation, along the segment, between the pose planned (the programmed pose
    /// turned by the angles above) and the pose reached, rad: within the rotation tolerance
    /// where the plan was followed exactly; larger where the follower reached the tool axis
    /// but turned about it differently (a joint clamped at its limit). 0 when the axis is not
    /// free.
    pub max_rotation_from_plan_rad: f64,
}

/// One knot of a rotation profile.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ProfileKnot {
    /// Path length from the start, m.
    pub path_length_m: f64,
    /// Segment (`j` for the move into waypoint `j`, 0 for the start).
    pub segment: usize,
    /// Rotation about the tool axis, rad.
    pub angle_rad: f64,
}

/// The `tool_axis` section of a check: whether the axis was free, whether the search ran
/// and why, and the rotation used per segment.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ToolAxisRotation {
    /// The tool is symmetric about its z axis (`tool_axis_free`).
    pub free: bool,
    /// The search ran.
    pub searched: bool,
    /// What happened.
    pub outcome: ToolAxisOutcome,
    /// Why, in words.
    pub reason: String,
    /// The verdict of the path as programmed (axis-free measure when free): feasible.
    pub programmed_feasible: bool,
    /// The path as programmed stays within the allowed deviation.
    pub programmed_within_max_deviation: bool,
    /// The search's bounds and resolution.
    pub params: ToolAxisParams,
    /// Knots of the search (0 when it did not run).
    pub knots: usize,
    /// Candidate angles per knot (0 when it did not run).
    pub candidates: usize,
    /// Per segment, the rotation used.
    pub segments: Vec<SegmentRotation>,
    /// The profile at the knots (empty when the path was not rotated).
    pub profile: Vec<ProfileKnot>,
}

impl ToolAxisRotation {
    /// The section of a path that is not rotated, `outcome` saying why.
    pub fn unrotated(
        path: &Path,
        free: bool,
        outcome: ToolAxisOutcome,
        reason: String,
        params: ToolAxisParams,
    ) -> ToolAxisRotation {
        ToolAxisRotation {
            free,
            searched: false,
            outcome,
            reason,
            programmed_feasible: false,
            programmed_within_max_deviation: false,
            params,
            knots: 0,
            candidates: 0,
            segments: (1..path.len())
                .map(|j| SegmentRotation {
                    from: j - 1,
                    to: j,
                    start_rad: 0.0,
                    end_rad: 0.0,
                    min_rad: 0.0,
                    max_rad: 0.0,
                    max_rate_rad_per_m: 0.0,
                    max_rotation_from_plan_rad: 0.0,
                })
                .collect(),
            profile: Vec::new(),
        }
    }

    /// The section of a check whose tool axis is not free.
    pub fn not_free(path: &Path) -> ToolAxisRotation {
        Self::unrotated(
            path,
            false,
            ToolAxisOutcome::NotFree,
            "the tool axis is not free (tool_axis_free = false): the orientation is followed as programmed".into(),
            ToolAxisParams::default(),
        )
    }

    /// Whether the path was rotated.
    pub fn rotated(&self) -> bool {
        self.outcome == ToolAxisOutcome::Rotated
    }
}

/// The outcome of [`regenerate_tool_axis_free`]: the regeneration used (rotated or as
/// programmed, measured with [`measure_tool_axis_free`]) and the rotation section.
#[derive(Debug, Clone)]
pub struct ToolAxisSearch {
    /// The regeneration used, in the terms of the original path (its waypoints, segments and
    /// samples); the desired pose of each sample is the pose tracked, `pose * Rz(psi)`.
    pub chosen: Regeneration,
    /// What was searched and the rotation used.
    pub rotation: ToolAxisRotation,
}

/// Measures `regen` as a tool-axis-free path (see the module docs): each sample's rotation
/// deviation becomes the angle between the desired and achieved tool z axes, and a sample
/// within the position tolerance and within the rotation tolerance of that angle counts as
/// converged.
pub fn measure_tool_axis_free(regen: &mut Regeneration) {
    let (tol_p, tol_r) = (
        regen.params.position_tolerance_m,
        regen.params.rotation_tolerance_rad,
    );
    for s in &mut regen.samples {
        let a = s.achieved.rotation * Vector3::z();
        let d = s.desired.rotation * Vector3::z();
        let angle = axis_angle(&a, &d);
        s.rotation_deviation_rad = angle;
        if !s.converged && s.position_deviation_m <= tol_p && angle <= tol_r {
            s.converged = true;
        }
    }
}

/// The angle between two unit vectors, accurate near 0 and pi.
fn axis_angle(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Per segment, the largest full rotation deviation of a sample from the pose it tracked
/// (before [`measure_tool_axis_free`]); the start sample counts with the first segment.
fn rotation_from_plan(regen: &Regeneration) -> Vec<f64> {
    let n = regen.path.len().saturating_sub(1);
    let mut out = vec![0.0_f64; n];
    for s in &regen.samples {
        if let Some(slot) = out.get_mut(s.segment.max(1) - 1) {
            *slot = slot.max(s.rotation_deviation_rad);
        }
    }
    out
}

fn set_rotation_from_plan(rotation: &mut ToolAxisRotation, errors: &[f64]) {
    for (seg, e) in rotation.segments.iter_mut().zip(errors) {
        seg.max_rotation_from_plan_rad = *e;
    }
}

/// `(feasible, within_max_deviation, -samples with a reason)`: larger is better.
fn rank(regen: &Regeneration) -> (bool, bool, i64) {
    let v = regen.verdict();
    let bad = regen
        .samples
        .iter()
        .enumerate()
        .filter(|(k, s)| !sample_reasons(s, &regen.params, *k == 0).is_empty())
        .count();
    (v.feasible, v.within_max_deviation, -(bad as i64))
}

/// Follows `path` from `start` with the tool axis free: as programmed first (measured with
/// [`measure_tool_axis_free`]); when that is infeasible or beyond the allowed deviation, the
/// rotation about the tool axis is searched (see the module docs) and the better of the two
/// is returned.
///
/// # Errors
/// As [`crate::follow_path_with`]; [`PathError::InvalidParameter`] for bad `axis`
/// parameters (checked before anything is followed).
pub fn regenerate_tool_axis_free(
    robot: &Robot,
    path: &Path,
    start: &[f64],
    params: &Params,
    axis: &ToolAxisParams,
) -> Result<ToolAxisSearch> {
    axis.validate()?;
    let programmed = follow_path_with(robot, path, start, params, &mut |_, _| {})?;
    search_tool_axis(robot, programmed, axis, &NoProgress)
}

/// The decision of [`regenerate_tool_axis_free`] for a path already followed as programmed
/// (`programmed`, from any start: its start joints are the start of the search), reporting one
/// step "tool-axis search" to `progress` (one unit per column of candidates).
///
/// # Errors
/// As [`regenerate_tool_axis_free`].
pub fn search_tool_axis(
    robot: &Robot,
    mut programmed: Regeneration,
    axis: &ToolAxisParams,
    progress: &dyn Progress,
) -> Result<ToolAxisSearch> {
    axis.validate()?;
    // Exactly as programmed (every rotation counted): only then is nothing changed.
    let exact = programmed.verdict();
    let plan = rotation_from_plan(&programmed);
    measure_tool_axis_free(&mut programmed);
    let v = programmed.verdict();
    let path = programmed.path.clone();
    let as_programmed = AsProgrammed {
        feasible: v.feasible,
        within_max_deviation: v.within_max_deviation,
        plan,
    };
    if exact.feasible && exact.within_max_deviation {
        let reason =
            "feasible as programmed within the allowed deviation: not searched, no rotation";
        let rotation = ToolAxisRotation::unrotated(
            &path,
            true,
            ToolAxisOutcome::FeasibleAsProgrammed,
            reason.into(),
            *axis,
        );
        return Ok(as_programmed.keep(programmed, rotation));
    }
    let params = programmed.params.clone();
    let knots = match knots_of(&path, &params, axis) {
        Ok(k) => k,
        Err(reason) => {
            let rotation =
                ToolAxisRotation::unrotated(&path, true, ToolAxisOutcome::TooLarge, reason, *axis);
            return Ok(as_programmed.keep(programmed, rotation));
        }
    };
    let angles = candidate_angles(axis);
    let start = programmed.start_joints.clone();
    let nodes = score_nodes(robot, &params, &knots, &angles, &start, progress)?;
    let choice = best_profile(&knots, &nodes, &angles, axis, &params);
    let psi: Vec<f64> = choice.iter().map(|&i| angles[i]).collect();
    let dense = match rotated_path(&path, &knots, &psi, &params) {
        Ok(d) => d,
        Err(reason) => {
            let mut rotation =
                ToolAxisRotation::unrotated(&path, true, ToolAxisOutcome::TooLarge, reason, *axis);
            rotation.knots = knots.len();
            rotation.candidates = angles.len();
            return Ok(as_programmed.keep(programmed, rotation));
        }
    };
    let followed = follow_path_with(robot, &dense.path, &start, &params, &mut |_, _| {})?;
    let mut rotated = remap(followed, &dense, &path);
    let rotated_plan = rotation_from_plan(&rotated);
    measure_tool_axis_free(&mut rotated);
    // Better by the verdict; on a tie, the one that keeps closer to its plan (the path as
    // programmed may pass only because a clamped joint turned the tool about its axis).
    let (rr, pr) = (rank(&rotated), rank(&programmed));
    let max = |e: &[f64]| e.iter().fold(0.0_f64, |a, b| a.max(*b));
    let better = rr > pr || (rr == pr && max(&rotated_plan) < max(&as_programmed.plan));
    if better {
        let mut rotation = rotated_rotation(&path, &knots, &psi, angles.len(), axis);
        set_rotation_from_plan(&mut rotation, &rotated_plan);
        Ok(ToolAxisSearch {
            chosen: rotated,
            rotation: as_programmed.finish(rotation),
        })
    } else {
        let rotation = not_improved(&path, knots.len(), angles.len(), axis);
        Ok(as_programmed.keep(programmed, rotation))
    }
}

/// The rotation section of a path kept as programmed because the best rotation about the tool
/// axis, searched over `knots` knots of `candidates` angles each, was not better.
fn not_improved(
    path: &Path,
    knots: usize,
    candidates: usize,
    axis: &ToolAxisParams,
) -> ToolAxisRotation {
    let mut rotation = ToolAxisRotation::unrotated(
        path,
        true,
        ToolAxisOutcome::NoImprovement,
        "not feasible as programmed; the best rotation about the tool axis found was not better: kept as programmed".into(),
        *axis,
    );
    rotation.searched = true;
    rotation.knots = knots;
    rotation.candidates = candidates;
    rotation
}

/// The verdict of the path as programmed, measured with the tool axis free, and its rotation
/// from the plan per segment: what every rotation section of a search states.
struct AsProgrammed {
    feasible: bool,
    within_max_deviation: bool,
    plan: Vec<f64>,
}

impl AsProgrammed {
    /// `rotation` with the programmed path's verdict, and its rotation from the plan where
    /// the path was not rotated.
    fn finish(&self, mut rotation: ToolAxisRotation) -> ToolAxisRotation {
        rotation.programmed_feasible = self.feasible;
        rotation.programmed_within_max_deviation = self.within_max_deviation;
        if !rotation.rotated() {
            set_rotation_from_plan(&mut rotation, &self.plan);
        }
        rotation
    }

    /// The search result that keeps the path as programmed, with `rotation` saying why.
    fn keep(&self, programmed: Regeneration, rotation: ToolAxisRotation) -> ToolAxisSearch {
        ToolAxisSearch {
            chosen: programmed,
            rotation: self.finish(rotation),
        }
    }
}

/// The rotation section of a path rotated by `psi` (one angle per knot, chosen among
/// `candidates` angles each).
fn rotated_rotation(
    path: &Path,
    knots: &[Knot],
    psi: &[f64],
    candidates: usize,
    axis: &ToolAxisParams,
) -> ToolAxisRotation {
    ToolAxisRotation {
        free: true,
        searched: true,
        outcome: ToolAxisOutcome::Rotated,
        reason: format!(
            "not feasible as programmed; rotated about the tool axis ({} knots, {} candidate angles each, at most {:.3} deg/mm)",
            knots.len(),
            candidates,
            axis.max_rate_rad_per_m.to_degrees() * 1e-3
        ),
        programmed_feasible: false,
        programmed_within_max_deviation: false,
        params: *axis,
        knots: knots.len(),
        candidates,
        segments: segment_rotations(path, knots, psi),
        profile: knots
            .iter()
            .zip(psi)
            .map(|(k, &a)| ProfileKnot {
                path_length_m: k.arc_m,
                segment: k.segment,
                angle_rad: a,
            })
            .collect(),
    }
}

/// A point of the path where a rotation is chosen.
#[derive(Debug, Clone, Copy)]
struct Knot {
    /// The programmed pose there.
    pose: Isometry3<f64>,
    /// Path length from the start, m.
    arc_m: f64,
    /// The segment it lies on (0 for the start).
    segment: usize,
    /// Fraction of the segment.
    t: f64,
    /// Straight distance from the previous knot, m.
    step_m: f64,
    /// Follower samples from the previous knot (at least 1).
    samples: usize,
    /// The end of a joint move (no joint-step check from the previous knot).
    joint_move: bool,
}

/// The knots of `path`, or why the path is too large to search.
fn knots_of(
    path: &Path,
    params: &Params,
    axis: &ToolAxisParams,
) -> std::result::Result<Vec<Knot>, String> {
    let mut knots = vec![Knot {
        pose: path.waypoints[0].pose,
        arc_m: 0.0,
        segment: 0,
        t: 0.0,
        step_m: 0.0,
        samples: 1,
        joint_move: false,
    }];
    let mut arc = 0.0;
    for j in 1..path.len() {
        let (a, b) = (&path.waypoints[j - 1].pose, &path.waypoints[j].pose);
        let len = (b.translation.vector - a.translation.vector).norm();
        match path.waypoints[j].move_type {
            MoveType::Joint => {
                arc += len;
                knots.push(Knot {
                    pose: *b,
                    arc_m: arc,
                    segment: j,
                    t: 1.0,
                    step_m: len,
                    samples: 1,
                    joint_move: true,
                });
            }
            MoveType::Linear => {
                let parts = (len / axis.knot_spacing_m).ceil().max(1.0);
                if !(parts.is_finite() && knots.len() as f64 + parts <= MAX_TOOL_AXIS_KNOTS as f64)
                {
                    return Err(format!(
                        "not searched: the path needs more than {MAX_TOOL_AXIS_KNOTS} knots at {} mm spacing (segment {j} -> {})",
                        axis.knot_spacing_m * 1e3,
                        j + 1
                    ));
                }
                let parts = parts as usize;
                let lm = LinearMove::new(a, b, params.step_length_m, params.step_angle_rad);
                let samples = lm.samples.div_ceil(parts).max(1);
                for m in 1..=parts {
                    let t = m as f64 / parts as f64;
                    knots.push(Knot {
                        pose: if m == parts { *b } else { lm.at(t) },
                        arc_m: arc + len * t,
                        segment: j,
                        t,
                        step_m: len / parts as f64,
                        samples,
                        joint_move: false,
                    });
                }
                arc += len;
            }
        }
    }
    if knots.len() > MAX_TOOL_AXIS_KNOTS {
        return Err(format!(
            "not searched: the path has {} knots, at most {MAX_TOOL_AXIS_KNOTS}",
            knots.len()
        ));
    }
    let nodes = knots.len() * axis.candidate_count();
    if nodes > MAX_TOOL_AXIS_NODES {
        return Err(format!(
            "not searched: {} knots x {} candidate angles = {nodes} IK solves, at most {MAX_TOOL_AXIS_NODES} (use a larger knot spacing or grid step)",
            knots.len(),
            axis.candidate_count()
        ));
    }
    Ok(knots)
}

/// The candidate angles, ascending: `(i - h) * grid_step` for `i = 0..=2h`.
fn candidate_angles(axis: &ToolAxisParams) -> Vec<f64> {
    let h = axis.half_count();
    (0..=2 * h)
        .map(|i| (i as f64 - h as f64) * axis.grid_step_rad)
        .collect()
}

/// The pose `pose * Rz(psi)`.
fn turned(pose: &Isometry3<f64>, psi: f64) -> Isometry3<f64> {
    let mut p = *pose;
    p.rotation *= UnitQuaternion::from_axis_angle(&Vector3::z_axis(), psi);
    p
}

/// One scored candidate.
#[derive(Debug, Clone)]
struct Node {
    /// Joints of its solve (the best iterate when not reached).
    q: Vec<f64>,
    /// Reached within the path tolerances.
    ok: bool,
    /// Score (see the module docs); meaningful when `ok`.
    score: f64,
}

fn score_of(robot: &Robot, q: &[f64], params: &Params) -> f64 {
    let w = robot.yoshikawa(q).unwrap_or(0.0);
    let dlim = q
        .iter()
        .zip(robot.limits())
        .map(|(v, l)| (v - l.lower).min(l.upper - v))
        .fold(f64::INFINITY, f64::min);
    (w / params.w0).min(dlim / LIMIT_MARGIN_RAD).min(SCORE_CAP)
}

fn solve_node(
    solver: &mut IterativeSolver<LevenbergMarquardt>,
    robot: &Robot,
    params: &Params,
    target: &Isometry3<f64>,
    seed: &[f64],
) -> Result<Node> {
    let sol = solver.attempt_from(target, seed)?;
    let score = score_of(robot, &sol.q, params);
    Ok(Node {
        ok: sol.converged,
        score,
        q: sol.q,
    })
}

/// Scores every candidate of every knot: `nodes[i][k]` is candidate `i` at knot `k`.
fn score_nodes(
    robot: &Robot,
    params: &Params,
    knots: &[Knot],
    angles: &[f64],
    start: &[f64],
    progress: &dyn Progress,
) -> Result<Vec<Vec<Node>>> {
    let config = ik_config(params, KNOT_ITERATIONS, FAR_MAX_JOINT_STEP);
    let far = ik_config(params, params.max_iterations_far, FAR_MAX_JOINT_STEP);
    let mut solver = IterativeSolver::new(robot.clone(), LevenbergMarquardt::default(), far)?;
    // Knot 0: the programmed pose from the start joints, then outwards in angle, each
    // candidate seeded by its neighbour, so the candidates are one continuous family.
    let h = angles.len() / 2;
    let mut first: Vec<Option<Node>> = vec![None; angles.len()];
    first[h] = Some(solve_node(
        &mut solver,
        robot,
        params,
        &turned(&knots[0].pose, angles[h]),
        start,
    )?);
    solver.set_config(config)?;
    for side in [1_isize, -1] {
        let mut prev = h;
        for step in 1..=h {
            let i = (h as isize + side * step as isize) as usize;
            let seed = first[prev]
                .as_ref()
                .map(|n| n.q.clone())
                .unwrap_or_default();
            let node = solve_node(
                &mut solver,
                robot,
                params,
                &turned(&knots[0].pose, angles[i]),
                &seed,
            )?;
            first[i] = Some(node);
            prev = i;
        }
    }
    progress.begin("tool-axis search", angles.len() as u64);
    let columns: Vec<Result<Vec<Node>>> = first
        .into_par_iter()
        .enumerate()
        .map(|(i, node0)| {
            let mut solver = solver.clone();
            let node0 = node0.unwrap_or(Node {
                q: start.to_vec(),
                ok: false,
                score: 0.0,
            });
            let mut seed = node0.q.clone();
            let mut column = Vec::with_capacity(knots.len());
            column.push(node0);
            for knot in &knots[1..] {
                let node = solve_node(
                    &mut solver,
                    robot,
                    params,
                    &turned(&knot.pose, angles[i]),
                    &seed,
                )?;
                if node.ok {
                    seed.clone_from(&node.q);
                }
                column.push(node);
            }
            progress.advance(1);
            Ok(column)
        })
        .collect();
    progress.finish();
    columns.into_iter().collect()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::dense::psi_at;
    use super::profile::max_index_step;
    use super::*;

    #[test]
    fn interpolation_between_knots_is_linear_and_ends_on_the_knots() {
        let seg = [(0.5, 1.0), (1.0, 3.0)];
        assert_eq!(psi_at(&seg, 0.0, 0.0), 0.0);
        assert!((psi_at(&seg, 0.0, 0.25) - 0.5).abs() < 1e-15);
        assert!((psi_at(&seg, 0.0, 0.5) - 1.0).abs() < 1e-15);
        assert!((psi_at(&seg, 0.0, 0.75) - 2.0).abs() < 1e-15);
        assert!((psi_at(&seg, 0.0, 1.0) - 3.0).abs() < 1e-15);
    }

    #[test]
    fn candidate_grid_is_symmetric_and_bounded() {
        let axis = ToolAxisParams::default();
        let a = candidate_angles(&axis);
        assert_eq!(a.len(), 73);
        assert_eq!(a[36], 0.0);
        assert!((a[0] + std::f64::consts::PI).abs() < 1e-12);
        assert!((a[72] - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn index_step_never_exceeds_the_rate() {
        let axis = ToolAxisParams::default();
        for step_mm in [0.0, 1.0, 9.99, 10.0, 25.0] {
            let r = max_index_step(&axis, step_mm * 1e-3);
            assert!(
                r as f64 * axis.grid_step_rad <= axis.max_rate_rad_per_m * step_mm * 1e-3 + 1e-9
            );
        }
        assert_eq!(max_index_step(&axis, 0.01), 1);
    }
}
