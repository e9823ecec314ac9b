//! The `report.json` document.
//!
//! ```json
//! {"schema_version": 3, "frame": "base", "units": "SI", "feasible": true, "samples": 101, "max_position_deviation_m": 0.0, "max_rotation_deviation_rad": 0.0,
//!  "max_joint_step_rad": 0.001, "segments": [{"from": 0, "to": 1, "move": "L", "feasible": true, "reasons": []}],
//!  "waypoints": [{"index": 0, "position_deviation_m": 0.0, "rotation_deviation_rad": 0.0, "feasible": true}],
//!  "singular_regions": [{"start_m": 0.1, "end_m": 0.2, "min_manipulability": 0.004}],
//!  "approach_segments": [{"from": 5, "to": 6, "length_error_m": 0.0, "angle_error_rad": 0.0, "preserved": true}]}
//! ```
//!
//! plus the context a reader needs: the robot, the step rule, the parameters, the start joints,
//! the smallest manipulability, whether the deviation stayed within its bound, and (when a
//! branch search ran) the branches tried. Path-length positions are metres from the path's
//! start; every quantity is SI.

use robocal_pathregen::{
    ApproachCheck, BranchCandidate, JointSpeedExcess, Params, Reason, Regeneration, SegmentVerdict,
    SingularRegion, ToolAxisRotation, W0Basis, WaypointVerdict, WristFlip,
};

/// The version of the `report.json` layout this crate writes; raised when a field changes
/// meaning or is removed, or a field a reader must not overlook is added (2: the
/// registration's bounds per waypoint, `uncertainty_95_m`, `uncertainty_95_rad`,
/// `extrapolated`, and the `uncertainty` section of a calibration; 3: a program's per-motion
/// verdicts `program.motions` and `program_order`, which lists the motions the program's
/// entry routine never reaches and a check therefore did not check).
pub const REPORT_SCHEMA_VERSION: u32 = 3;

/// The `report.json` document (see the module docs).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Report {
    /// The layout version, [`REPORT_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The frame every pose of the report is in (`base`: the robot base frame).
    pub frame: String,
    /// Units of every quantity: `SI` (metres, radians; names end in `_m`, `_rad`).
    pub units: String,
    /// Whether the desired path can be followed within `epsilon` everywhere.
    pub feasible: bool,
    /// Whether the regenerated path stays within the allowed deviation everywhere.
    pub within_max_deviation: bool,
    /// Number of samples.
    pub samples: usize,
    /// Largest position deviation of the regenerated path, m.
    pub max_position_deviation_m: f64,
    /// Largest rotation deviation, rad.
    pub max_rotation_deviation_rad: f64,
    /// Largest joint step between consecutive linear-move samples, rad.
    pub max_joint_step_rad: f64,
    /// Smallest manipulability along the path.
    pub min_manipulability: f64,
    /// Length of the desired path, m.
    pub path_length_m: f64,
    /// Robot name.
    pub robot: String,
    /// Step rule name.
    pub rule: String,
    /// The parameters used.
    pub params: Params,
    /// The joints the check started from, rad (the seed of the solve onto the first
    /// waypoint: the given start joints, or the chosen branch).
    pub start_joints_rad: Vec<f64>,
    /// The start joints the user gave, rad (`null` when none were given).
    pub start_joints_given: Option<Vec<f64>>,
    /// The joints of the first waypoint's sample: where the path starts, rad.
    pub start_joints_used: Vec<f64>,
    /// Whether the path starts on another IK branch than the given start joints (only with
    /// `allow_branch_change`; false when none were given).
    pub branch_changed: bool,
    /// Per joint, whether it is revolute (for the summary's units).
    #[serde(skip)]
    pub revolute: Vec<bool>,
    /// Per segment.
    pub segments: Vec<SegmentVerdict>,
    /// Per waypoint.
    pub waypoints: Vec<WaypointVerdict>,
    /// Where `W < W0`.
    pub singular_regions: Vec<SingularRegion>,
    /// Every `approach` segment.
    pub approach_segments: Vec<ApproachCheck>,
    /// Where a joint turns far beyond the tool within a short TCP travel (`wrist-flip`; the
    /// thresholds are `params.wrist_flip_angle_rad` and `params.wrist_flip_travel_m`).
    pub wrist_flips: Vec<WristFlip>,
    /// Where the programmed speed needs a joint rate beyond the model's velocity limit
    /// (`joint-speed`), per segment and joint.
    pub joint_speed: Vec<JointSpeedExcess>,
    /// The rotation about the tool axis: whether the axis is free (`tool_axis_free`),
    /// whether the search ran and why, and the angle used per segment (rad; all zero when the
    /// path was not rotated).
    pub tool_axis: ToolAxisRotation,
    /// The start branches tried by the bounded-deviation search (empty when none ran).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub branches: Vec<BranchCandidate>,
    /// Extra top-level sections (the calibration's transforms, for `robocal calibrate`).
    #[serde(flatten, skip_serializing_if = "serde_json::Map::is_empty")]
    pub extra: serde_json::Map<String, serde_json::Value>,
}

impl Report {
    /// The report of a regeneration on `robot_name`.
    pub fn new(regen: &Regeneration, robot_name: &str) -> Report {
        let v = regen.verdict();
        Report {
            schema_version: REPORT_SCHEMA_VERSION,
            frame: "base".into(),
            units: "SI".into(),
            feasible: v.feasible,
            within_max_deviation: v.within_max_deviation,
            samples: regen.samples.len(),
            max_position_deviation_m: v.max_position_deviation_m,
            max_rotation_deviation_rad: v.max_rotation_deviation_rad,
            max_joint_step_rad: v.max_joint_step_rad,
            min_manipulability: v.min_manipulability,
            path_length_m: regen.samples.last().map_or(0.0, |s| s.path_length_m),
            robot: robot_name.to_string(),
            rule: regen.rule.clone(),
            params: regen.params.clone(),
            start_joints_rad: regen.start_joints.clone(),
            start_joints_given: None,
            start_joints_used: if regen.samples.is_empty() {
                regen.start_joints.clone()
            } else {
                regen.sample_joints(0).to_vec()
            },
            branch_changed: false,
            revolute: vec![true; regen.n_joints],
            segments: v.segments,
            waypoints: v.waypoints,
            singular_regions: v.singular_regions,
            approach_segments: v.approach_segments,
            wrist_flips: v.wrist_flips,
            joint_speed: v.joint_speed,
            tool_axis: ToolAxisRotation::not_free(&regen.path),
            branches: Vec::new(),
            extra: serde_json::Map::new(),
        }
    }

    /// Records the start joints the user gave (`None`: a branch was chosen) and whether each
    /// joint is revolute; sets [`Report::branch_changed`].
    pub fn set_start(&mut self, given: Option<&[f64]>, revolute: impl IntoIterator<Item = bool>) {
        self.revolute = revolute.into_iter().collect();
        self.start_joints_given = given.map(<[f64]>::to_vec);
        self.branch_changed = given.is_some_and(|q| q != self.start_joints_rad.as_slice());
    }

    /// The start lines of the summary: the branch chosen, or the given joints kept or
    /// changed, joint by joint (1-based joint numbers, degrees or mm).
    fn start_summary(&self) -> String {
        let unit = |i: usize| {
            if self.revolute.get(i).copied().unwrap_or(true) {
                (1.0_f64.to_degrees(), "deg")
            } else {
                (1e3, "mm")
            }
        };
        let list = |q: &[f64]| {
            q.iter()
                .enumerate()
                .map(|(i, v)| format!("{:.3}", v * unit(i).0))
                .collect::<Vec<_>>()
                .join(", ")
        };
        match &self.start_joints_given {
            None => format!(
                "  start: no start joints given; the IK branch of the first waypoint was chosen: ({}) {}\n",
                list(&self.start_joints_used),
                if self.revolute.iter().all(|r| *r) {
                    "deg"
                } else {
                    "deg / mm"
                }
            ),
            Some(_) if !self.branch_changed => {
                "  start: from the given start joints (IK branch kept)\n".to_string()
            }
            Some(given) => {
                let mut out = String::from(
                    "  START BRANCH CHANGED (allowed): the path starts on another IK branch than the given start joints:\n",
                );
                for (i, (g, u)) in given.iter().zip(&self.start_joints_used).enumerate() {
                    let (f, name) = unit(i);
                    out.push_str(&format!(
                        "    joint {}: {:.3} -> {:.3} {name} (change {:+.3})\n",
                        i + 1,
                        g * f,
                        u * f,
                        (u - g) * f
                    ));
                }
                out
            }
        }
    }

    /// The tool-axis lines of the summary (nothing when the axis is not free): whether the
    /// rotation search ran, and the rotation used per segment, degrees.
    pub fn tool_axis_summary(&self) -> String {
        let t = &self.tool_axis;
        if !t.free {
            return String::new();
        }
        let mut unplanned = String::new();
        for s in &t.segments {
            if s.max_rotation_from_plan_rad > self.params.max_deviation_rotation_rad {
                unplanned.push_str(&format!(
                    "    segment {} -> {}: the tool turned up to {:.2} deg about its axis beyond the plan (a joint held at its limit)\n",
                    s.from + 1,
                    s.to + 1,
                    s.max_rotation_from_plan_rad.to_degrees()
                ));
            }
        }
        if !t.rotated() {
            return format!("  tool axis free: {}\n{unplanned}", t.reason);
        }
        let mut out = format!(
            "  TOOL TURNED about its z axis (tool_axis_free; at most {:.3} deg/mm, +-{:.1} deg):\n",
            t.params.max_rate_rad_per_m.to_degrees() * 1e-3,
            t.params.max_angle_rad.to_degrees()
        );
        for s in &t.segments {
            out.push_str(&format!(
                "    segment {} -> {}: {:+.1} -> {:+.1} deg (range {:+.1} .. {:+.1} deg)\n",
                s.from + 1,
                s.to + 1,
                s.start_rad.to_degrees(),
                s.end_rad.to_degrees(),
                s.min_rad.to_degrees(),
                s.max_rad.to_degrees()
            ));
        }
        out.push_str(&unplanned);
        out
    }

    /// `W0` and how it was chosen: `0.0100 (given)`, `0.0062 = 0.62 x the robot's median W
    /// 0.0100 over 4096 joint samples`.
    pub fn w0_text(&self) -> String {
        match self.params.w0_basis {
            W0Basis::Absolute => format!("{} (given)", self.params.w0),
            basis => format!("{:.4} = {}", self.params.w0, basis.describe()),
        }
    }

    /// The document as pretty-printed JSON (deterministic: fields in declaration order).
    /// Non-finite numbers (an infinite `W` of a path without samples) become `null`.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// A few lines a robot programmer can act on.
    pub fn summary(&self) -> String {
        self.summary_named(&[])
    }

    /// [`Report::summary`] with the waypoints named by `names` (one per waypoint, as a robot
    /// program calls them: `glue.script:12`, `deburr.ls:14 (line 5: P[9])`) instead of their
    /// 1-based index, each followed by its distance along the path; a waypoint beyond
    /// `names` keeps its index.
    pub fn summary_named(&self, names: &[String]) -> String {
        let names = WaypointNames(names);
        let mut out = String::new();
        out.push_str(&format!("{}\n", self.verdict_line()));
        out.push_str(&format!(
            "  {} samples over {:.1} mm; max deviation {:.3} mm / {:.3} deg; smallest W {:.4} (W0 = {}); largest joint step {:.3} deg\n",
            self.samples,
            self.path_length_m * 1e3,
            self.max_position_deviation_m * 1e3,
            self.max_rotation_deviation_rad.to_degrees(),
            self.min_manipulability,
            self.w0_text(),
            self.max_joint_step_rad.to_degrees()
        ));
        out.push_str(&self.start_summary());
        out.push_str(&self.tool_axis_summary());
        self.infeasible_lines(names, &mut out);
        self.stretch_lines(names, &mut out);
        self.approach_lines(names, &mut out);
        out
    }

    /// The first line of the summary: the verdict in words.
    fn verdict_line(&self) -> &'static str {
        if self.feasible && self.tool_axis.rotated() {
            "NOT FEASIBLE as programmed; FEASIBLE with the tool turned about its z axis (tool_axis_free, see below)"
        } else if self.feasible {
            "FEASIBLE: the robot follows the path within tolerance"
        } else if self.within_max_deviation {
            "NOT FEASIBLE as programmed, but the regenerated path stays within the allowed deviation"
        } else {
            "NOT FEASIBLE: the regenerated path deviates beyond the allowed maximum"
        }
    }

    /// One line per infeasible segment and per infeasible waypoint, with the reasons and the
    /// deviation.
    fn infeasible_lines(&self, names: WaypointNames, out: &mut String) {
        for s in self.segments.iter().filter(|s| !s.feasible) {
            let reasons: Vec<&str> = s.reasons.iter().map(|r| r.as_str()).collect();
            out.push_str(&format!(
                "  segment {} -> {} ({}): {} (max deviation {:.3} mm)\n",
                names.name(s.from),
                names.name(s.to),
                s.move_type.as_str(),
                reasons.join(", "),
                s.max_position_deviation_m * 1e3
            ));
        }
        for w in self.waypoints.iter().filter(|w| !w.feasible) {
            let reasons: Vec<&str> = w.reasons.iter().map(|r| r.as_str()).collect();
            out.push_str(&format!(
                "  point {}: {} (deviation {:.3} mm / {:.3} deg)\n",
                names.name(w.index),
                reasons.join(", "),
                w.position_deviation_m * 1e3,
                w.rotation_deviation_rad.to_degrees()
            ));
        }
    }

    /// One line per problem over a stretch of the path: near-singular regions, wrist flips
    /// and joint-speed excesses, with where they lie along the path.
    fn stretch_lines(&self, names: WaypointNames, out: &mut String) {
        for r in &self.singular_regions {
            out.push_str(&format!(
                "  near-singular from {:.1} mm to {:.1} mm along the path (W down to {:.5})\n",
                r.start_m * 1e3,
                r.end_m * 1e3,
                r.min_manipulability
            ));
        }
        for f in &self.wrist_flips {
            out.push_str(&format!(
                "  {}: joint {} turns {:+.1} deg while the tool turns {:.1} deg, from {:.1} mm to {:.1} mm along the path ({} -> {}; more than {:.0} deg within {:.0} mm)\n",
                Reason::WristFlip.as_str(),
                f.joint + 1,
                f.turn_rad.to_degrees(),
                f.tool_rotation_rad.to_degrees(),
                f.start_m * 1e3,
                f.end_m * 1e3,
                names.name(f.segments[0].max(1) - 1),
                names.name(f.segments[1]),
                self.params.wrist_flip_angle_rad.to_degrees(),
                self.params.wrist_flip_travel_m * 1e3
            ));
        }
        for e in &self.joint_speed {
            let (f, unit) = if self.revolute.get(e.joint).copied().unwrap_or(true) {
                (1.0_f64.to_degrees(), "deg/s")
            } else {
                (1e3, "mm/s")
            };
            out.push_str(&format!(
                "  {}: joint {} needs {:.1} {unit} (limit {:.1} {unit}) at {:.1} mm/s in {} -> {}, at {:.1} mm along the path ({} sample(s) over)\n",
                Reason::JointSpeed.as_str(),
                e.joint + 1,
                e.required_rad_per_s * f,
                e.limit_rad_per_s * f,
                e.speed_m_s * 1e3,
                names.name(e.segment.saturating_sub(1)),
                names.name(e.segment),
                e.at_m * 1e3,
                e.samples_over
            ));
        }
    }

    /// One line per approach segment: whether its length and direction were preserved.
    fn approach_lines(&self, names: WaypointNames, out: &mut String) {
        for a in &self.approach_segments {
            out.push_str(&format!(
                "  approach {} -> {}: {} (length error {:.3} mm, direction error {:.3} deg)\n",
                names.name(a.from),
                names.name(a.to),
                if a.preserved {
                    "preserved"
                } else {
                    "NOT preserved"
                },
                a.length_error_m * 1e3,
                a.angle_error_rad.to_degrees()
            ));
        }
    }
}

/// The names of the waypoints in a summary, one per waypoint; a waypoint beyond them is
/// called by its 1-based index.
#[derive(Debug, Clone, Copy)]
struct WaypointNames<'a>(&'a [String]);

impl WaypointNames<'_> {
    /// The name of waypoint `w` (0-based).
    fn name(self, w: usize) -> String {
        match self.0.get(w) {
            Some(n) => n.clone(),
            None => (w + 1).to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use robocal_kinematics::builtin;
    use robocal_pathregen::{Path, Waypoint, follow_path};

    fn regen() -> Regeneration {
        let robot = builtin("indy7").unwrap();
        let q0 = [0.2, -0.4, -1.0, 0.3, -1.2, 0.1];
        let a = robot.fk(&q0).unwrap();
        let mut b = a;
        b.translation.vector.x += 0.01;
        let path = Path::new(vec![Waypoint::linear(a), Waypoint::linear(b)]);
        follow_path(&robot, &path, &q0, &Params::default()).unwrap()
    }

    #[test]
    fn a_changed_start_branch_is_printed_joint_by_joint_in_degrees() {
        let r = regen();
        let mut report = Report::new(&r, "indy7");
        let given = [0.2 + 1.0_f64.to_radians(), -0.4, -1.0, 0.3, -1.2, 0.1];
        report.set_start(Some(&given), [true; 6]);
        assert!(report.branch_changed);
        let text = report.summary();
        assert!(text.contains("START BRANCH CHANGED"), "{text}");
        let used = report.start_joints_used[0].to_degrees();
        let line = format!(
            "joint 1: {:.3} -> {:.3} deg (change {:+.3})",
            given[0].to_degrees(),
            used,
            used - given[0].to_degrees()
        );
        assert!(text.contains(&line), "{text}\n{line}");
        assert!(text.contains("joint 6:"), "{text}");
        let json: serde_json::Value = serde_json::from_str(&report.to_json()).unwrap();
        assert_eq!(json["branch_changed"], true);
        assert_eq!(json["start_joints_given"].as_array().unwrap().len(), 6);
    }

    #[test]
    fn kept_and_chosen_starts_are_said() {
        let r = regen();
        let mut report = Report::new(&r, "indy7");
        report.set_start(Some(&r.start_joints.clone()), [true; 6]);
        assert!(!report.branch_changed);
        assert!(report.summary().contains("IK branch kept"));
        report.set_start(None, [true; 6]);
        assert!(!report.branch_changed);
        assert!(report.summary().contains("no start joints given"));
    }
}
