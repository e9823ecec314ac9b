//! Verdicts: per sample, per segment, per waypoint and for the whole path, with reasons.
//!
//! A sample *follows the path* when its IK solve ended within `epsilon`. Otherwise the reason
//! is the first that applies of (after `unreachable` for a waypoint with no IK solution):
//!
//! - `singular`: the step rule damped (`mu > 0`, i.e. `W < W0` for eq 3.17) and the deviation
//!   stayed above `epsilon`: the damped path departs from the desired one (thesis 3.2);
//! - `joint-limit`: a joint was clamped at its limit and the deviation stayed above `epsilon`;
//! - `unreachable`: neither, and still not within `epsilon` after `M` iterations (the target
//!   is out of reach, or too far from the warm start for one sample's iterations); and always
//!   for a waypoint whose pose has no IK solution at all (a random-restart search found none).
//!
//! Independently, `joint-jump` marks a linear-move sample whose largest joint change from the
//! previous sample exceeds `max_joint_step_rad` (a configuration flip), and `deviation` one whose
//! deviation exceeds the allowed maximum. A segment's reasons are the union of its samples';
//! the path is feasible when every waypoint and every segment is.
//!
//! Two reasons look at stretches of samples rather than one sample (they mark the segments
//! the stretch lies in, and are listed in [`Verdict::wrist_flips`] and
//! [`Verdict::joint_speed`]):
//!
//! - `wrist-flip`: along consecutive linear moves, a revolute joint turns by more than
//!   [`Params::wrist_flip_angle_rad`] (90 deg) beyond the tool's own rotation within
//!   [`Params::wrist_flip_travel_m`] (200 mm) of TCP travel: with `q` the joint and `theta`
//!   the desired orientation's accumulated rotation angle along the path,
//!   `|q(b) - q(a)| - (theta(b) - theta(a)) > angle` for samples `a < b` with
//!   `s(b) - s(a) <= travel`. This is the J4/J6 swing near J5 = 0 that a path can follow
//!   exactly (no damping, no deviation) and a robot cannot make at process speed; a joint
//!   move is interpolated in joint space and never counts.
//! - `joint-speed`: where a linear move has a programmed TCP speed `v` and a joint has a
//!   velocity limit, the rate the joint needs, `|dq/ds| * v` (the joint change per path length
//!   between consecutive samples times the speed), exceeds the limit. Pure reorientations
//!   (no TCP travel) are not rated: their speed is not a path speed.

use crate::check::{Regeneration, Sample};
use crate::params::Params;
use crate::path::{MoveType, Path};

/// Singular regions closer than this many samples are reported as one.
const REGION_GAP: usize = 10;

/// Why a sample, a segment or a path is not feasible.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum Reason {
    /// Damping was active and the deviation stayed above `epsilon`.
    Singular,
    /// Not within `epsilon` without damping or clamping: out of reach.
    Unreachable,
    /// A joint limit stopped the solve short of the target.
    JointLimit,
    /// A joint step between samples above the limit (configuration flip).
    JointJump,
    /// Deviation beyond the allowed maximum.
    Deviation,
    /// A joint turns far beyond the tool within a short TCP travel (see the module docs).
    WristFlip,
    /// A joint would exceed its velocity limit at the programmed speed.
    JointSpeed,
}

impl Reason {
    /// As written in `report.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            Reason::Singular => "singular",
            Reason::Unreachable => "unreachable",
            Reason::JointLimit => "joint-limit",
            Reason::JointJump => "joint-jump",
            Reason::Deviation => "deviation",
            Reason::WristFlip => "wrist-flip",
            Reason::JointSpeed => "joint-speed",
        }
    }
}

/// The verdict of one segment `from -> to`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SegmentVerdict {
    /// Waypoint the segment starts at.
    pub from: usize,
    /// Waypoint it ends at.
    pub to: usize,
    /// `J` or `L`.
    #[serde(rename = "move")]
    pub move_type: MoveType,
    /// No reasons.
    pub feasible: bool,
    /// Why not, sorted, without duplicates.
    pub reasons: Vec<Reason>,
    /// Samples in the segment (its end waypoint included, its start excluded).
    pub samples: usize,
    /// Largest position deviation in the segment, m.
    pub max_position_deviation_m: f64,
    /// Largest rotation deviation, rad.
    pub max_rotation_deviation_rad: f64,
    /// Smallest manipulability.
    pub min_manipulability: f64,
    /// Largest joint step between samples, rad.
    pub max_joint_step_rad: f64,
}

/// The deviation at one waypoint.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct WaypointVerdict {
    /// Waypoint index (0-based).
    pub index: usize,
    /// m.
    pub position_deviation_m: f64,
    /// rad.
    pub rotation_deviation_rad: f64,
    /// The waypoint's sample has no reasons.
    pub feasible: bool,
    /// Why not.
    pub reasons: Vec<Reason>,
    /// Manipulability at the regenerated joints.
    pub manipulability: f64,
    /// Regenerated joints, rad.
    pub joints_rad: Vec<f64>,
    /// The 95 % bound of the waypoint's position error that the registration of the work
    /// object leaves, m; set by the caller that corrected the path (`None`, and absent from
    /// JSON, otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uncertainty_95_m: Option<f64>,
    /// The 95 % bound of its rotation error, rad (as `uncertainty_95_m`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uncertainty_95_rad: Option<f64>,
    /// The waypoint lies outside the region the measured points span (grown by its margin),
    /// so its correction is extrapolated (as `uncertainty_95_m`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub extrapolated: Option<bool>,
}

/// A run of consecutive samples whose regenerated joints have `W < W0`, where eq 3.17 damps.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SingularRegion {
    /// Path length at the first damped sample, m from the path's start.
    pub start_m: f64,
    /// Path length at the last damped sample, m.
    pub end_m: f64,
    /// Smallest manipulability in the region.
    pub min_manipulability: f64,
    /// Largest position deviation in the region, m.
    pub max_position_deviation_m: f64,
    /// Largest rotation deviation in the region, rad.
    pub max_rotation_deviation_rad: f64,
    /// First and last sample index.
    pub samples: [usize; 2],
}

/// A stretch where a joint turns far beyond the tool's own rotation (`wrist-flip`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct WristFlip {
    /// The joint, 0-based.
    pub joint: usize,
    /// Path length where the turn starts, m from the path's start.
    pub start_m: f64,
    /// Path length where it ends, m.
    pub end_m: f64,
    /// The joint's turn between the two, rad (signed).
    pub turn_rad: f64,
    /// The desired orientation's rotation between the two, rad.
    pub tool_rotation_rad: f64,
    /// The segments (the 1-based index of the waypoint each moves into, as
    /// [`SegmentVerdict::to`]) the stretch lies in, first and last.
    pub segments: [usize; 2],
    /// First and last sample index.
    pub samples: [usize; 2],
}

/// The fastest a joint would have to move in one segment, where that exceeds its limit
/// (`joint-speed`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct JointSpeedExcess {
    /// The joint, 0-based.
    pub joint: usize,
    /// The segment (`to`, as [`SegmentVerdict::to`]).
    pub segment: usize,
    /// Path length of the fastest sample, m.
    pub at_m: f64,
    /// The programmed TCP speed of the segment, m/s.
    pub speed_m_s: f64,
    /// The joint rate needed there, rad/s (m/s for a prismatic joint).
    pub required_rad_per_s: f64,
    /// The joint's velocity limit.
    pub limit_rad_per_s: f64,
    /// Samples of the segment beyond the limit.
    pub samples_over: usize,
}

/// Whether an approach segment kept its length and direction.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ApproachCheck {
    /// Start waypoint.
    pub from: usize,
    /// End waypoint.
    pub to: usize,
    /// Length of the desired segment, m.
    pub length_m: f64,
    /// `| |a| - |d| |` with `a`, `d` the regenerated and desired segment vectors, m.
    pub length_error_m: f64,
    /// Angle between `a` and `d`, rad.
    pub angle_error_rad: f64,
    /// Both within the approach tolerances.
    pub preserved: bool,
}

/// The verdict of a whole path.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Verdict {
    /// Every waypoint and segment feasible.
    pub feasible: bool,
    /// No sample deviates beyond the allowed maximum (the regenerated path is acceptable).
    pub within_max_deviation: bool,
    /// Largest position deviation, m.
    pub max_position_deviation_m: f64,
    /// Largest rotation deviation, rad.
    pub max_rotation_deviation_rad: f64,
    /// Largest joint step between consecutive linear-move samples, rad.
    pub max_joint_step_rad: f64,
    /// Smallest manipulability along the path.
    pub min_manipulability: f64,
    /// Per segment.
    pub segments: Vec<SegmentVerdict>,
    /// Per waypoint.
    pub waypoints: Vec<WaypointVerdict>,
    /// Where damping was active.
    pub singular_regions: Vec<SingularRegion>,
    /// Every `approach` segment.
    pub approach_segments: Vec<ApproachCheck>,
    /// Where a joint turns far beyond the tool (`wrist-flip`).
    pub wrist_flips: Vec<WristFlip>,
    /// Per segment and joint, where the programmed speed needs more than the joint's
    /// velocity limit (`joint-speed`).
    pub joint_speed: Vec<JointSpeedExcess>,
}

/// The reasons of one sample (see the module docs). `first` is the start sample, which has no
/// previous sample to jump from.
pub fn sample_reasons(sample: &Sample, params: &Params, first: bool) -> Vec<Reason> {
    let mut r = Vec::new();
    if !sample.converged {
        r.push(if sample.reachable == Some(false) {
            Reason::Unreachable
        } else if sample.damping > 0.0 {
            Reason::Singular
        } else if sample.clamped {
            Reason::JointLimit
        } else {
            Reason::Unreachable
        });
    }
    if !first && !sample.joint_move && sample.joint_step_rad > params.max_joint_step_rad {
        r.push(Reason::JointJump);
    }
    if sample.position_deviation_m > params.max_deviation_position_m
        || sample.rotation_deviation_rad > params.max_deviation_rotation_rad
    {
        r.push(Reason::Deviation);
    }
    r
}

/// Whether `sample` has any reason ([`sample_reasons`] is not empty), without building the
/// list. A path is feasible exactly when no sample has one.
pub fn sample_has_reason(sample: &Sample, params: &Params, first: bool) -> bool {
    !sample.converged
        || (!first && !sample.joint_move && sample.joint_step_rad > params.max_joint_step_rad)
        || sample.position_deviation_m > params.max_deviation_position_m
        || sample.rotation_deviation_rad > params.max_deviation_rotation_rad
}

/// Approach checks of `achieved` against `reference` (same waypoints) for the approach
/// segments of `reference`.
pub fn approach_checks(reference: &Path, achieved: &Path, params: &Params) -> Vec<ApproachCheck> {
    reference
        .approach_segments()
        .into_iter()
        .filter(|&(_, j)| j < achieved.len())
        .map(|(i, j)| {
            let d = reference.waypoints[j].pose.translation.vector
                - reference.waypoints[i].pose.translation.vector;
            let a = achieved.waypoints[j].pose.translation.vector
                - achieved.waypoints[i].pose.translation.vector;
            let length_error_m = (a.norm() - d.norm()).abs();
            let angle_error_rad = if a.norm() > 0.0 && d.norm() > 0.0 {
                a.angle(&d)
            } else if a.norm() == d.norm() {
                0.0
            } else {
                std::f64::consts::PI
            };
            ApproachCheck {
                from: i,
                to: j,
                length_m: d.norm(),
                length_error_m,
                angle_error_rad,
                preserved: length_error_m <= params.approach_length_tolerance_m
                    && angle_error_rad <= params.approach_angle_tolerance_rad,
            }
        })
        .collect()
}

/// A wrist flip being grown: (first sample, last sample, the pair of samples with the largest
/// turn).
type FlipRun = (usize, usize, usize, usize);

/// The sliding window of the wrist-flip check for one joint: monotone queues of the samples
/// that are candidates for `min(q - theta)` (`low`) and `max(q + theta)` (`high`) within the
/// window, and the flip being grown.
#[derive(Debug, Clone, Default)]
struct FlipWindow {
    low: std::collections::VecDeque<usize>,
    high: std::collections::VecDeque<usize>,
    open: Option<FlipRun>,
}

impl FlipWindow {
    /// Drops the samples before `window_start` and adds sample `k`; returns
    /// `(q_k - theta_k, q_k + theta_k)`.
    fn slide(
        &mut self,
        k: usize,
        window_start: usize,
        q: &impl Fn(usize) -> f64,
        theta: &[f64],
    ) -> (f64, f64) {
        let (lo, hi) = (&mut self.low, &mut self.high);
        while lo.front().is_some_and(|&j| j < window_start) {
            lo.pop_front();
        }
        while hi.front().is_some_and(|&j| j < window_start) {
            hi.pop_front();
        }
        let u = q(k) - theta[k];
        let v = q(k) + theta[k];
        while lo.back().is_some_and(|&j| q(j) - theta[j] >= u) {
            lo.pop_back();
        }
        lo.push_back(k);
        while hi.back().is_some_and(|&j| q(j) + theta[j] <= v) {
            hi.pop_back();
        }
        hi.push_back(k);
        (u, v)
    }

    /// Where the turn beyond the tool's rotation within the window exceeds `limit`, extends
    /// the open flip (a partner within it or a gap of at most `REGION_GAP` samples) or opens
    /// a new one; returns the flip this closes.
    fn grow(
        &mut self,
        k: usize,
        (u, v): (f64, f64),
        q: &impl Fn(usize) -> f64,
        theta: &[f64],
        limit: f64,
    ) -> Option<FlipRun> {
        let (a, b) = (self.low[0], self.high[0]);
        let up = u - (q(a) - theta[a]);
        let down = (q(b) + theta[b]) - v;
        let (excess, partner) = if up >= down { (up, a) } else { (down, b) };
        if excess > limit {
            let mut closed = None;
            self.open = match self.open {
                Some((s, e, pa, pb)) if partner <= e || k - e <= REGION_GAP => {
                    let best = (q(pb) - q(pa)).abs();
                    let (pa, pb) = if (q(k) - q(partner)).abs() > best {
                        (partner, k)
                    } else {
                        (pa, pb)
                    };
                    Some((s.min(partner), k, pa, pb))
                }
                other => {
                    closed = other;
                    Some((partner, k, partner, k))
                }
            };
            closed
        } else {
            None
        }
    }
}

/// What [`Regeneration::verdict`] sums over the samples: the segment verdicts and the
/// path's largest deviations and joint step.
struct SegmentTotals {
    segments: Vec<SegmentVerdict>,
    max_position_deviation_m: f64,
    max_rotation_deviation_rad: f64,
    max_joint_step_rad: f64,
    /// No sample deviates by more than allowed.
    within: bool,
}

impl Regeneration {
    /// The verdict of this regeneration.
    pub fn verdict(&self) -> Verdict {
        let params = &self.params;
        let reasons: Vec<Vec<Reason>> = self
            .samples
            .iter()
            .enumerate()
            .map(|(k, s)| sample_reasons(s, params, k == 0))
            .collect();
        let totals = self.segment_totals(&reasons);
        let mut segments = totals.segments;
        let wrist_flips = self.wrist_flips();
        for f in &wrist_flips {
            for seg in &mut segments[f.segments[0].max(1) - 1..f.segments[1]] {
                if !seg.reasons.contains(&Reason::WristFlip) {
                    seg.reasons.push(Reason::WristFlip);
                }
            }
        }
        let joint_speed = self.joint_speed();
        for e in &joint_speed {
            let seg = &mut segments[e.segment - 1];
            if !seg.reasons.contains(&Reason::JointSpeed) {
                seg.reasons.push(Reason::JointSpeed);
            }
        }
        for seg in &mut segments {
            seg.reasons.sort();
            seg.feasible = seg.reasons.is_empty();
        }
        let waypoints = self.waypoint_verdicts(&reasons);
        let singular_regions = self.singular_regions();
        let approach_segments = approach_checks(&self.path, &self.regenerated_path(), params);
        let feasible = waypoints.iter().all(|w| w.feasible) && segments.iter().all(|s| s.feasible);
        Verdict {
            feasible,
            within_max_deviation: totals.within,
            max_position_deviation_m: totals.max_position_deviation_m,
            max_rotation_deviation_rad: totals.max_rotation_deviation_rad,
            max_joint_step_rad: totals.max_joint_step_rad,
            min_manipulability: self.min_manipulability(),
            segments,
            waypoints,
            singular_regions,
            approach_segments,
            wrist_flips,
            joint_speed,
        }
    }

    /// The per-segment verdicts from the samples and their `reasons` (before wrist flips and
    /// joint speed are added), and the largest deviations and joint step over the path.
    fn segment_totals(&self, reasons: &[Vec<Reason>]) -> SegmentTotals {
        let mut segments: Vec<SegmentVerdict> = (1..self.path.len())
            .map(|j| SegmentVerdict {
                from: j - 1,
                to: j,
                move_type: self.path.waypoints[j].move_type,
                feasible: true,
                reasons: Vec::new(),
                samples: 0,
                max_position_deviation_m: 0.0,
                max_rotation_deviation_rad: 0.0,
                min_manipulability: f64::INFINITY,
                max_joint_step_rad: 0.0,
            })
            .collect();
        let mut max_p: f64 = 0.0;
        let mut max_r: f64 = 0.0;
        let mut max_step: f64 = 0.0;
        let mut within = true;
        for (k, (s, r)) in self.samples.iter().zip(reasons).enumerate() {
            max_p = max_p.max(s.position_deviation_m);
            max_r = max_r.max(s.rotation_deviation_rad);
            if k > 0 && !s.joint_move {
                max_step = max_step.max(s.joint_step_rad);
            }
            if r.contains(&Reason::Deviation) {
                within = false;
            }
            if s.segment == 0 {
                continue;
            }
            let seg = &mut segments[s.segment - 1];
            seg.samples += 1;
            seg.max_position_deviation_m = seg.max_position_deviation_m.max(s.position_deviation_m);
            seg.max_rotation_deviation_rad =
                seg.max_rotation_deviation_rad.max(s.rotation_deviation_rad);
            seg.min_manipulability = seg.min_manipulability.min(s.manipulability);
            seg.max_joint_step_rad = seg.max_joint_step_rad.max(s.joint_step_rad);
            for reason in r {
                if !seg.reasons.contains(reason) {
                    seg.reasons.push(*reason);
                }
            }
        }
        SegmentTotals {
            segments,
            max_position_deviation_m: max_p,
            max_rotation_deviation_rad: max_r,
            max_joint_step_rad: max_step,
            within,
        }
    }

    /// The verdict of every waypoint: its sample's deviations, `reasons`, `W` and joints.
    fn waypoint_verdicts(&self, reasons: &[Vec<Reason>]) -> Vec<WaypointVerdict> {
        self.waypoint_samples
            .iter()
            .enumerate()
            .map(|(index, &k)| {
                let s = &self.samples[k];
                WaypointVerdict {
                    index,
                    position_deviation_m: s.position_deviation_m,
                    rotation_deviation_rad: s.rotation_deviation_rad,
                    feasible: reasons[k].is_empty(),
                    reasons: reasons[k].clone(),
                    manipulability: s.manipulability,
                    joints_rad: self.sample_joints(k).to_vec(),
                    uncertainty_95_m: None,
                    uncertainty_95_rad: None,
                    extrapolated: None,
                }
            })
            .collect()
    }

    /// The near-singular regions: runs of samples with `W < W0`, gaps of fewer than
    /// `REGION_GAP` samples bridged (a damped path near a singularity dips in and out of `W0`
    /// from sample to sample), each with its extent and worst values.
    fn singular_regions(&self) -> Vec<SingularRegion> {
        let mut runs: Vec<[usize; 2]> = Vec::new();
        for (k, s) in self.samples.iter().enumerate() {
            if s.manipulability < self.params.w0 {
                match runs.last_mut() {
                    Some(last) if k - last[1] <= REGION_GAP => last[1] = k,
                    _ => runs.push([k, k]),
                }
            }
        }
        runs.into_iter()
            .map(|[a, b]| {
                let run = &self.samples[a..=b];
                SingularRegion {
                    start_m: run[0].path_length_m,
                    end_m: run[run.len() - 1].path_length_m,
                    min_manipulability: run
                        .iter()
                        .map(|s| s.manipulability)
                        .fold(f64::INFINITY, f64::min),
                    max_position_deviation_m: run
                        .iter()
                        .map(|s| s.position_deviation_m)
                        .fold(0.0, f64::max),
                    max_rotation_deviation_rad: run
                        .iter()
                        .map(|s| s.rotation_deviation_rad)
                        .fold(0.0, f64::max),
                    samples: [a, b],
                }
            })
            .collect()
    }

    /// Whether sample `k` lies on a linear move (segment `j > 0` moving linearly into `j`).
    fn on_linear_move(&self, k: usize) -> bool {
        let seg = self.samples[k].segment;
        seg > 0
            && self
                .path
                .waypoints
                .get(seg)
                .is_some_and(|w| w.move_type == MoveType::Linear)
    }

    /// The wrist flips of this regeneration (see the module docs): one sliding window of TCP
    /// travel per stretch of linear moves, with monotone queues of `q - theta` (its minimum)
    /// and `q + theta` (its maximum) per joint, so the check is linear in the sample count.
    pub fn wrist_flips(&self) -> Vec<WristFlip> {
        let params = &self.params;
        let n = self.samples.len();
        let nj = self.n_joints;
        if n < 2 {
            return Vec::new();
        }
        let theta = self.accumulated_rotation();
        let q = |k: usize, i: usize| self.joints[k * nj + i];
        let mut windows: Vec<FlipWindow> = vec![FlipWindow::default(); nj];
        let mut window_start = 0;
        let mut flips = Vec::new();
        for k in 0..n {
            if k == 0 || !self.on_linear_move(k) {
                // A joint move (or the start) begins a new stretch at this sample.
                for w in &mut windows {
                    w.low.clear();
                    w.high.clear();
                }
                window_start = k;
            }
            while self.samples[k].path_length_m - self.samples[window_start].path_length_m
                > params.wrist_flip_travel_m
            {
                window_start += 1;
            }
            for (i, window) in windows.iter_mut().enumerate() {
                let qi = |j: usize| q(j, i);
                let (u, v) = window.slide(k, window_start, &qi, &theta);
                if !self.revolute.get(i).copied().unwrap_or(true) {
                    continue;
                }
                if let Some(done) = window.grow(k, (u, v), &qi, &theta, params.wrist_flip_angle_rad)
                {
                    flips.push(self.wrist_flip(i, done, &theta));
                }
            }
        }
        for (i, w) in windows.into_iter().enumerate() {
            if let Some(done) = w.open {
                flips.push(self.wrist_flip(i, done, &theta));
            }
        }
        flips.sort_by(|x, y| x.samples.cmp(&y.samples).then(x.joint.cmp(&y.joint)));
        flips
    }

    /// `theta_k`, the accumulated rotation angle of the desired orientation up to sample `k`
    /// (`theta_0 = 0`).
    fn accumulated_rotation(&self) -> Vec<f64> {
        let n = self.samples.len();
        let mut theta = vec![0.0; n];
        for k in 1..n {
            theta[k] = theta[k - 1]
                + self.samples[k - 1]
                    .desired
                    .rotation
                    .angle_to(&self.samples[k].desired.rotation);
        }
        theta
    }

    /// The wrist flip of `joint` over the run `(first, last, pa, pb)` of samples, its turn
    /// measured between the pair `pa`, `pb`.
    fn wrist_flip(&self, joint: usize, run: FlipRun, theta: &[f64]) -> WristFlip {
        let (a, b, pa, pb) = run;
        let q = |k: usize| self.joints[k * self.n_joints + joint];
        WristFlip {
            joint,
            start_m: self.samples[a].path_length_m,
            end_m: self.samples[b].path_length_m,
            turn_rad: q(pb) - q(pa),
            tool_rotation_rad: theta[pb] - theta[pa],
            segments: [
                self.samples[a]
                    .segment
                    .max(self.samples[(a + 1).min(b)].segment),
                self.samples[b].segment,
            ],
            samples: [a, b],
        }
    }

    /// The joint-speed excesses of this regeneration (see the module docs): per segment with
    /// a programmed speed and joint with a velocity limit, the fastest sample beyond it.
    pub fn joint_speed(&self) -> Vec<JointSpeedExcess> {
        let nj = self.n_joints;
        if self.velocity_limits.iter().all(Option::is_none) {
            return Vec::new();
        }
        let mut out: Vec<JointSpeedExcess> = Vec::new();
        for k in 1..self.samples.len() {
            // (Sample k - 1 is then on the same stretch: the move's start waypoint or its
            // previous sample.)
            if !self.on_linear_move(k) {
                continue;
            }
            let seg = self.samples[k].segment;
            let Some(speed) = self.path.waypoints[seg].speed_m_s else {
                continue;
            };
            let ds = self.samples[k].path_length_m - self.samples[k - 1].path_length_m;
            if !(speed.is_finite() && speed > 0.0 && ds > 0.0) {
                continue;
            }
            for i in 0..nj {
                let Some(limit) = self.velocity_limits.get(i).copied().flatten() else {
                    continue;
                };
                let rate =
                    (self.joints[k * nj + i] - self.joints[(k - 1) * nj + i]).abs() / ds * speed;
                if rate <= limit {
                    continue;
                }
                let at_m = self.samples[k].path_length_m;
                match out.iter_mut().find(|e| e.segment == seg && e.joint == i) {
                    Some(e) => {
                        e.samples_over += 1;
                        if rate > e.required_rad_per_s {
                            e.required_rad_per_s = rate;
                            e.at_m = at_m;
                        }
                    }
                    None => out.push(JointSpeedExcess {
                        joint: i,
                        segment: seg,
                        at_m,
                        speed_m_s: speed,
                        required_rad_per_s: rate,
                        limit_rad_per_s: limit,
                        samples_over: 1,
                    }),
                }
            }
        }
        out
    }
}
