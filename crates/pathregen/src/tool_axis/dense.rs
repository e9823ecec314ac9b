//! The rotated path of the tool-axis search at the follower's resolution, and its regeneration
//! mapped back onto the original path.

use super::{Knot, MAX_TOOL_AXIS_SAMPLES, SegmentRotation, turned};
use crate::check::Regeneration;
use crate::params::Params;
use crate::path::{MoveType, Path, Waypoint};
use crate::sampling::LinearMove;

/// The rotated path at the follower's resolution and, per waypoint of it, the original
/// segment and waypoint.
pub(super) struct DensePath {
    pub(super) path: Path,
    /// Per waypoint of `path`: `(segment of the original path, original waypoint)`.
    origin: Vec<(usize, Option<usize>)>,
    /// Per original waypoint, its index in `path`.
    waypoint_index: Vec<usize>,
}

/// Rotation at fraction `t` of segment `j`, linear between the knots (`psi_prev` at `t = 0`).
pub(super) fn psi_at(seg: &[(f64, f64)], psi_prev: f64, t: f64) -> f64 {
    let mut t0 = 0.0;
    let mut p0 = psi_prev;
    for &(t1, p1) in seg {
        if t <= t1 {
            return if t1 > t0 {
                p0 + (p1 - p0) * (t - t0) / (t1 - t0)
            } else {
                p1
            };
        }
        t0 = t1;
        p0 = p1;
    }
    p0
}

/// The path rotated by `psi` (one angle per knot), sampled so that the follower takes one
/// sample per waypoint (see the module docs), or why it is too large.
pub(super) fn rotated_path(
    path: &Path,
    knots: &[Knot],
    psi: &[f64],
    params: &Params,
) -> std::result::Result<DensePath, String> {
    let mut out = DensePath {
        path: Path::new(vec![Waypoint {
            pose: turned(&path.waypoints[0].pose, psi[0]),
            // A turned pose is no longer the commanded joints' FK.
            joints: None,
            ..path.waypoints[0].clone()
        }]),
        origin: vec![(0, Some(0))],
        waypoint_index: vec![0],
    };
    let mut k = 1;
    let mut psi_prev = psi[0];
    for j in 1..path.len() {
        let mut seg: Vec<(f64, f64)> = Vec::new();
        while k < knots.len() && knots[k].segment == j {
            seg.push((knots[k].t, psi[k]));
            k += 1;
        }
        let end_psi = seg.last().map_or(psi_prev, |s| s.1);
        let w = &path.waypoints[j];
        match w.move_type {
            MoveType::Joint => {
                out.path.waypoints.push(Waypoint {
                    pose: turned(&w.pose, end_psi),
                    joints: None,
                    ..w.clone()
                });
                out.origin.push((j, Some(j)));
            }
            MoveType::Linear => out.push_linear_move(path, j, (&seg, psi_prev), params)?,
        }
        out.waypoint_index.push(out.path.len() - 1);
        psi_prev = end_psi;
    }
    Ok(out)
}

impl DensePath {
    /// Appends the samples of the linear move into waypoint `j` of `path`, turned by the
    /// rotation interpolated between the knots `seg` of the segment (`psi_prev` at its
    /// start): as many as the follower's steps need for the move's length and its angle plus
    /// the rotation's variation, or why that is too many.
    fn push_linear_move(
        &mut self,
        path: &Path,
        j: usize,
        (seg, psi_prev): (&[(f64, f64)], f64),
        params: &Params,
    ) -> std::result::Result<(), String> {
        // Slightly inside the follower's steps, so rounding never splits a dense step in two.
        let step_l = params.step_length_m * (1.0 - 1e-9);
        let step_a = params.step_angle_rad * (1.0 - 1e-9);
        let w = &path.waypoints[j];
        let a = &path.waypoints[j - 1].pose;
        let lm = LinearMove::new(a, &w.pose, params.step_length_m, params.step_angle_rad);
        let mut variation = 0.0;
        let mut p = psi_prev;
        for s in seg {
            variation += (s.1 - p).abs();
            p = s.1;
        }
        let n = (lm.length_m() / step_l)
            .ceil()
            .max(((lm.angle_rad() + variation) / step_a).ceil())
            .max(1.0);
        if !(n.is_finite() && self.path.len() as f64 + n <= MAX_TOOL_AXIS_SAMPLES as f64) {
            return Err(format!(
                "not searched: the rotated path needs more than {MAX_TOOL_AXIS_SAMPLES} samples (segment {j} -> {})",
                j + 1
            ));
        }
        let n = n as usize;
        for m in 1..=n {
            let t = m as f64 / n as f64;
            let base = if m == n { w.pose } else { lm.at(t) };
            let pose = turned(&base, psi_at(seg, psi_prev, t));
            if m == n {
                self.path.waypoints.push(Waypoint {
                    pose,
                    joints: None,
                    ..w.clone()
                });
                self.origin.push((j, Some(j)));
            } else {
                self.path.waypoints.push(Waypoint {
                    pose,
                    move_type: MoveType::Linear,
                    tags: Vec::new(),
                    speed_m_s: w.speed_m_s,
                    joints: None,
                });
                self.origin.push((j, None));
            }
        }
        Ok(())
    }
}

/// The regeneration of the dense path in the terms of the original one.
pub(super) fn remap(mut regen: Regeneration, dense: &DensePath, original: &Path) -> Regeneration {
    for s in &mut regen.samples {
        let (segment, _) = dense.origin[s.segment];
        let waypoint = s.waypoint.and_then(|m| dense.origin[m].1);
        s.segment = segment;
        s.waypoint = waypoint;
    }
    regen.waypoint_samples = dense
        .waypoint_index
        .iter()
        .map(|&m| regen.waypoint_samples[m])
        .collect();
    regen.path = original.clone();
    regen
}

/// The rotation per segment of a profile.
pub(super) fn segment_rotations(path: &Path, knots: &[Knot], psi: &[f64]) -> Vec<SegmentRotation> {
    let mut out = Vec::with_capacity(path.len().saturating_sub(1));
    let mut k = 1;
    let mut prev = psi[0];
    for j in 1..path.len() {
        let mut r = SegmentRotation {
            from: j - 1,
            to: j,
            start_rad: prev,
            end_rad: prev,
            min_rad: prev,
            max_rad: prev,
            max_rate_rad_per_m: 0.0,
            max_rotation_from_plan_rad: 0.0,
        };
        let mut last = prev;
        while k < knots.len() && knots[k].segment == j {
            let p = psi[k];
            r.min_rad = r.min_rad.min(p);
            r.max_rad = r.max_rad.max(p);
            if knots[k].step_m > 0.0 {
                r.max_rate_rad_per_m = r.max_rate_rad_per_m.max((p - last).abs() / knots[k].step_m);
            }
            last = p;
            k += 1;
        }
        r.end_rad = last;
        prev = last;
        out.push(r);
    }
    out
}
