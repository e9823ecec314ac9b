//! The report model: what the human report says, in plain fields (SI units inside).
//!
//! [`ReportInput`] is filled by the front end: the [`RegistrationSummary`] from the
//! registration step (how the work object moved, the residuals), the [`PathSummary`] from
//! the feasibility check or regeneration ([`PathSummary::from_regeneration`] builds it from
//! a [`Regeneration`] and its [`Verdict`]). [`ReportInput::next_steps`] derives the advice
//! at the end of the report from the rest.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use robocal_pathregen::{Path, Regeneration, Verdict};

/// Everything the report says.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReportInput {
    /// Title (e.g. the cell or program name).
    pub title: String,
    /// The command that produced the run (`calibrate`, `regenerate`, ...).
    pub command: String,
    /// The robot model's name.
    pub robot: String,
    /// The tool calibration, when the run calibrated the tool first (a cell's `[tcp]`).
    pub tool: Option<ToolSummary>,
    /// The registration, when the run measured the work object.
    pub registration: Option<RegistrationSummary>,
    /// The path check or regeneration, when the run had a path.
    pub path: Option<PathSummary>,
    /// Further remarks, one paragraph each (e.g. warnings of the run).
    pub notes: Vec<String>,
}

/// One pose of a tool calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct ToolPoseRow {
    /// The pose as the user named it (its line in the poses file).
    pub label: String,
    /// `point`, `z` or `x`.
    pub role: String,
    /// Distance of the TCP from the fixed point in this pose, m (`point` rows only).
    pub residual_m: Option<f64>,
    /// The same with this pose left out of the fit, m.
    pub leave_one_out_m: Option<f64>,
    /// Flagged as a likely outlier.
    pub outlier: bool,
}

/// The tool (TCP) calibration in human terms.
#[derive(Debug, Clone, PartialEq)]
pub struct ToolSummary {
    /// The poses file as named.
    pub poses: String,
    /// `4point`, `5point` or `6point`.
    pub method: String,
    /// The calibrated tool, flange to TCP (flange frame).
    pub calibrated: Isometry3<f64>,
    /// The tool the cell states beside the calibration, if any.
    pub stated: Option<Isometry3<f64>>,
    /// The tool the run used.
    pub used: Isometry3<f64>,
    /// Which one that is (`calibrated`, `override`).
    pub used_name: String,
    /// 95 % bound of the TCP position, m.
    pub uncertainty_95_m: f64,
    /// 95 % bound of the tool orientation, rad; `None` when it was given, not measured.
    pub uncertainty_95_rad: Option<f64>,
    /// The fixed point in the robot base frame, m.
    pub point_base: Vector3<f64>,
    /// RMS of the residuals, m.
    pub rms_m: f64,
    /// Every pose.
    pub rows: Vec<ToolPoseRow>,
    /// Warnings of the calibration and of the choice of tool.
    pub warnings: Vec<String>,
}

/// One measured point pair's residual.
#[derive(Debug, Clone, PartialEq)]
pub struct PairResidual {
    /// The pair as the user named it (its label or its 1-based row in the pairs file).
    pub label: String,
    /// Distance between the measured point and the fitted transform of its CAD point, m.
    pub residual_m: f64,
    /// The same with this pair left out of the fit, m (when computed).
    pub leave_one_out_m: Option<f64>,
    /// Whether the registration flagged it as an outlier.
    pub outlier: bool,
}

/// The registration in human terms.
#[derive(Debug, Clone, PartialEq)]
pub struct RegistrationSummary {
    /// How the fit was made (e.g. `rigid (Kabsch)`, `affine`).
    pub method: String,
    /// How the work object moved, in the robot base frame: the transform that takes a CAD
    /// point to where it was measured (`p_measured = correction * p_cad`).
    pub correction: Isometry3<f64>,
    /// Name of the corrected frame (e.g. the work object's name in the program).
    pub frame_name: String,
    /// The corrected work-object frame in the robot base frame, to load into the controller.
    pub corrected_frame: Isometry3<f64>,
    /// Root mean square of the residuals, m.
    pub rms_m: f64,
    /// The residual RMS the cell considers acceptable, m (advice when exceeded).
    pub acceptable_rms_m: f64,
    /// Every pair's residual.
    pub pairs: Vec<PairResidual>,
    /// The corrected frame in each controller's notation, as the caller's program dialects
    /// write it (the CLI passes `robocal_programs::notations`); printed as given.
    pub notations: Vec<ControllerPose>,
}

impl RegistrationSummary {
    /// The largest residual, m (0 without pairs).
    pub fn max_residual_m(&self) -> f64 {
        self.pairs.iter().map(|p| p.residual_m).fold(0.0, f64::max)
    }

    /// The rotation of [`RegistrationSummary::correction`]: angle (rad) and unit axis (the
    /// x axis for no rotation).
    pub fn rotation_axis_angle(&self) -> (f64, Vector3<f64>) {
        axis_angle(&self.correction.rotation)
    }
}

fn axis_angle(q: &UnitQuaternion<f64>) -> (f64, Vector3<f64>) {
    match q.axis_angle() {
        Some((axis, angle)) => (angle, axis.into_inner()),
        None => (0.0, Vector3::x()),
    }
}

/// The verdict of one segment (or program line) of the path.
#[derive(Debug, Clone, PartialEq)]
pub struct VerdictRow {
    /// What the user calls it: `P3 -> P4`, or with a program line `line 12 (P3 -> P4)`.
    pub label: String,
    /// The program line of the segment's target waypoint (1-based), when known.
    pub line: Option<usize>,
    /// Waypoint the segment starts at (0-based index).
    pub from: usize,
    /// Waypoint the segment ends at.
    pub to: usize,
    /// Where the segment starts along the path, m.
    pub start_m: f64,
    /// Where it ends, m.
    pub end_m: f64,
    /// Whether every sample of it is feasible.
    pub feasible: bool,
    /// Why not (as `report.json` writes them: `singular`, `unreachable`, ...).
    pub reasons: Vec<String>,
    /// Largest position deviation, m.
    pub max_position_deviation_m: f64,
    /// Largest rotation deviation, rad.
    pub max_rotation_deviation_rad: f64,
    /// Smallest manipulability.
    pub min_manipulability: f64,
    /// Where along the segment the first infeasible sample lies, m (when there is one).
    pub first_problem_m: Option<f64>,
}

/// A stretch of the path near a singularity (`W < W0`).
#[derive(Debug, Clone, PartialEq)]
pub struct IntervalRow {
    /// Start along the path, m.
    pub start_m: f64,
    /// End along the path, m.
    pub end_m: f64,
    /// Smallest `W` in it.
    pub min_manipulability: f64,
    /// Largest position deviation in it, m.
    pub max_position_deviation_m: f64,
}

/// The error bar of one corrected waypoint: how far it may be from the truth because the
/// work object was measured with noise (95 %, see `robocal_registration::uncertainty`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaypointBound {
    /// Position bound, m.
    pub position_95_m: f64,
    /// Rotation bound, rad.
    pub rotation_95_rad: f64,
    /// The waypoint lies outside the region of the measured points (its correction is
    /// extrapolated).
    pub extrapolated: bool,
}

/// How one waypoint was changed by the correction and by the regeneration.
#[derive(Debug, Clone, PartialEq)]
pub struct WaypointChange {
    /// The waypoint as the user calls it (`P3`, `line 12`).
    pub label: String,
    /// Distance CAD -> corrected position, m (when the CAD path is known).
    pub correction_m: Option<f64>,
    /// Distance corrected -> regenerated position, m.
    pub regeneration_m: f64,
    /// Rotation corrected -> regenerated, rad.
    pub regeneration_rad: f64,
    /// The error bar of the corrected waypoint (calibrations only; see
    /// [`PathSummary::set_bounds`]).
    pub bound: Option<WaypointBound>,
}

/// The path part of the report.
#[derive(Debug, Clone, PartialEq)]
pub struct PathSummary {
    /// Whether the whole path is feasible.
    pub feasible: bool,
    /// Whether every sample stayed within the allowed maximum deviation.
    pub within_max_deviation: bool,
    /// Number of samples.
    pub samples: usize,
    /// Length of the desired path, m.
    pub path_length_m: f64,
    /// Largest position deviation, m.
    pub max_position_deviation_m: f64,
    /// Largest rotation deviation, rad.
    pub max_rotation_deviation_rad: f64,
    /// Allowed maximum position deviation, m.
    pub allowed_position_m: f64,
    /// Allowed maximum rotation deviation, rad.
    pub allowed_rotation_rad: f64,
    /// Smallest manipulability.
    pub min_manipulability: f64,
    /// Damping threshold `W0`.
    pub w0: f64,
    /// How `W0` was chosen (`given`, or relative to the robot's median `W`).
    pub w0_basis: String,
    /// Problems over stretches of the path (`wrist-flip`, `joint-speed`), in path order.
    pub stretches: Vec<StretchProblem>,
    /// Name of the IK step rule used.
    pub rule: String,
    /// One row per segment.
    pub rows: Vec<VerdictRow>,
    /// Stretches near a singularity.
    pub singular: Vec<IntervalRow>,
    /// Per-waypoint changes.
    pub changes: Vec<WaypointChange>,
}

/// A problem over a stretch of the path rather than one sample (`wrist-flip`,
/// `joint-speed`).
#[derive(Debug, Clone, PartialEq)]
pub struct StretchProblem {
    /// The reason, as `report.json` writes it.
    pub reason: String,
    /// The first and last segment of the stretch (their `to` waypoints, as [`VerdictRow::to`]).
    pub segments: [usize; 2],
    /// What happens there, in words with units.
    pub detail: String,
}

impl PathSummary {
    /// Sets the error bar of every waypoint (`bounds` in waypoint order; ignored unless
    /// there is one per waypoint).
    pub fn set_bounds(&mut self, bounds: &[WaypointBound]) {
        if bounds.len() == self.changes.len() {
            for (c, b) in self.changes.iter_mut().zip(bounds) {
                c.bound = Some(*b);
            }
        }
    }

    /// The same summary with the waypoints named by `labels` (one per waypoint, as a robot
    /// program calls them: `glue.script:12`, `deburr.ls:14 (line 5: P[9])`); rows are named
    /// `from -> to`. A waypoint beyond `labels` keeps its name.
    pub fn with_waypoint_labels(mut self, labels: &[String]) -> PathSummary {
        for r in &mut self.rows {
            if let (Some(a), Some(b)) = (labels.get(r.from), labels.get(r.to)) {
                r.label = format!("{a} -> {b}");
            }
        }
        for (c, l) in self.changes.iter_mut().zip(labels) {
            c.label = l.clone();
        }
        self
    }

    /// The path summary of a regeneration and its verdict. `cad` is the uncorrected path
    /// (for the size of the correction per waypoint), `waypoint_lines` the 1-based program
    /// line of each waypoint (when the path came from a robot program).
    pub fn from_regeneration(
        regen: &Regeneration,
        verdict: &Verdict,
        cad: Option<&Path>,
        waypoint_lines: Option<&[usize]>,
    ) -> PathSummary {
        let lines = WaypointLines(waypoint_lines);
        PathSummary {
            feasible: verdict.feasible,
            within_max_deviation: verdict.within_max_deviation,
            samples: regen.samples.len(),
            path_length_m: regen.samples.last().map_or(0.0, |s| s.path_length_m),
            max_position_deviation_m: verdict.max_position_deviation_m,
            max_rotation_deviation_rad: verdict.max_rotation_deviation_rad,
            allowed_position_m: regen.params.max_deviation_position_m,
            allowed_rotation_rad: regen.params.max_deviation_rotation_rad,
            min_manipulability: verdict.min_manipulability,
            w0: regen.params.w0,
            w0_basis: regen.params.w0_basis.describe(),
            stretches: stretch_problems(regen, verdict),
            rule: regen.rule.clone(),
            rows: verdict_rows(regen, verdict, lines),
            singular: verdict
                .singular_regions
                .iter()
                .map(|r| IntervalRow {
                    start_m: r.start_m,
                    end_m: r.end_m,
                    min_manipulability: r.min_manipulability,
                    max_position_deviation_m: r.max_position_deviation_m,
                })
                .collect(),
            changes: waypoint_changes(regen, cad, lines),
        }
    }
}

/// The 1-based program line of each waypoint, when the path came from a robot program.
#[derive(Debug, Clone, Copy)]
struct WaypointLines<'a>(Option<&'a [usize]>);

impl WaypointLines<'_> {
    /// The program line of waypoint `w` (0-based), if known.
    fn line_of(self, w: usize) -> Option<usize> {
        self.0.and_then(|l| l.get(w).copied())
    }

    /// What the report calls waypoint `w`: `line 12 (P3)`, or `P3` without a line.
    fn name_of(self, w: usize) -> String {
        match self.line_of(w) {
            Some(line) => format!("line {line} (P{})", w + 1),
            None => format!("P{}", w + 1),
        }
    }
}

/// One row per segment of the verdict: where it lies along the path, its verdict and
/// reasons, and where its first infeasible sample lies.
fn verdict_rows(regen: &Regeneration, verdict: &Verdict, lines: WaypointLines) -> Vec<VerdictRow> {
    let at = |w: usize| -> f64 {
        regen
            .waypoint_samples
            .get(w)
            .and_then(|&k| regen.samples.get(k))
            .map_or(0.0, |s| s.path_length_m)
    };
    verdict
        .segments
        .iter()
        .map(|s| {
            let first_problem_m = regen
                .samples
                .iter()
                .enumerate()
                .find(|(k, smp)| {
                    smp.segment == s.to
                        && !robocal_pathregen::sample_reasons(smp, &regen.params, *k == 0)
                            .is_empty()
                })
                .map(|(_, smp)| smp.path_length_m);
            VerdictRow {
                label: match lines.line_of(s.to) {
                    Some(line) => format!("line {line} (P{} -> P{})", s.from + 1, s.to + 1),
                    None => format!("P{} -> P{}", s.from + 1, s.to + 1),
                },
                line: lines.line_of(s.to),
                from: s.from,
                to: s.to,
                start_m: at(s.from),
                end_m: at(s.to),
                feasible: s.feasible,
                reasons: s.reasons.iter().map(|r| r.as_str().to_string()).collect(),
                max_position_deviation_m: s.max_position_deviation_m,
                max_rotation_deviation_rad: s.max_rotation_deviation_rad,
                min_manipulability: s.min_manipulability,
                first_problem_m,
            }
        })
        .collect()
}

/// How far the correction (from `cad`, when given) and the regeneration moved each waypoint
/// that has a sample; no error bars yet.
fn waypoint_changes(
    regen: &Regeneration,
    cad: Option<&Path>,
    lines: WaypointLines,
) -> Vec<WaypointChange> {
    regen
        .waypoint_samples
        .iter()
        .enumerate()
        .filter_map(|(w, &k)| {
            let s = regen.samples.get(k)?;
            let correction_m = cad
                .and_then(|c| c.waypoints.get(w))
                .map(|c| (s.desired.translation.vector - c.pose.translation.vector).norm());
            Some(WaypointChange {
                label: lines.name_of(w),
                correction_m,
                regeneration_m: (s.achieved.translation.vector - s.desired.translation.vector)
                    .norm(),
                regeneration_rad: s.achieved.rotation.angle_to(&s.desired.rotation),
                bound: None,
            })
        })
        .collect()
}

/// The stretch problems of a verdict, in words.
fn stretch_problems(regen: &Regeneration, verdict: &Verdict) -> Vec<StretchProblem> {
    let mut out: Vec<StretchProblem> = verdict
        .wrist_flips
        .iter()
        .map(|f| StretchProblem {
            reason: robocal_pathregen::Reason::WristFlip.as_str().into(),
            segments: f.segments,
            detail: format!(
                "joint {} turns {:+.1} deg while the tool turns {:.1} deg between {:.1} and {:.1} mm along the path (more than {:.0} deg within {:.0} mm)",
                f.joint + 1,
                f.turn_rad.to_degrees(),
                f.tool_rotation_rad.to_degrees(),
                f.start_m * 1e3,
                f.end_m * 1e3,
                regen.params.wrist_flip_angle_rad.to_degrees(),
                regen.params.wrist_flip_travel_m * 1e3
            ),
        })
        .collect();
    out.extend(verdict.joint_speed.iter().map(|e| {
        let (f, unit) = if regen.revolute.get(e.joint).copied().unwrap_or(true) {
            (1.0_f64.to_degrees(), "deg/s")
        } else {
            (1e3, "mm/s")
        };
        StretchProblem {
            reason: robocal_pathregen::Reason::JointSpeed.as_str().into(),
            segments: [e.segment, e.segment],
            detail: format!(
                "joint {} needs {:.1} {unit} at {:.1} mm along the path at the programmed {:.1} mm/s; its limit is {:.1} {unit}",
                e.joint + 1,
                e.required_rad_per_s * f,
                e.at_m * 1e3,
                e.speed_m_s * 1e3,
                e.limit_rad_per_s * f
            ),
        }
    }));
    out
}

/// A pose in one controller's notation.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ControllerPose {
    /// The controller (`ABB`, `KUKA`, `Universal Robots`, `Fanuc`).
    pub controller: &'static str,
    /// Units of the text.
    pub units: &'static str,
    /// The pose as the controller writes it.
    pub text: String,
}

fn num(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    // no "-0.000"
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

impl ReportInput {
    /// What to do next, derived from the registration and the verdict, most important first.
    pub fn next_steps(&self) -> Vec<String> {
        let mut steps = Vec::new();
        if let Some(reg) = &self.registration {
            registration_steps(reg, &mut steps);
        }
        if let Some(path) = &self.path {
            path_steps(path, &mut steps);
        }
        if steps.is_empty() {
            steps.push("Nothing to do: the run found no problem.".to_string());
        }
        steps
    }
}

/// The advice on the registration: re-measure each outlier, improve a fit whose RMS is above
/// the acceptable one, measure more than three pairs.
fn registration_steps(reg: &RegistrationSummary, steps: &mut Vec<String>) {
    for p in reg.pairs.iter().filter(|p| p.outlier) {
        steps.push(format!(
            "Re-measure point pair {} (residual {} mm{}): it disagrees with the other pairs; \
             a mis-touched point or a moved fixture. Fit again without it if it is wrong.",
            p.label,
            num(p.residual_m * 1e3, 2),
            p.leave_one_out_m
                .map(|l| format!(", {} mm when left out of the fit", num(l * 1e3, 2)))
                .unwrap_or_default()
        ));
    }
    if reg.rms_m > reg.acceptable_rms_m {
        steps.push(format!(
            "The registration RMS {} mm is above the acceptable {} mm: measure more points, \
             spread them wider over the work object, and check the tool centre point.",
            num(reg.rms_m * 1e3, 3),
            num(reg.acceptable_rms_m * 1e3, 3)
        ));
    }
    if reg.pairs.len() < 4 {
        steps.push(
            "Only three point pairs: the fit has no redundancy and cannot reveal a bad \
             point. Measure at least four, better six."
                .to_string(),
        );
    }
}

/// The advice for each reason a segment can have, in the order given: the reason as
/// `report.json` writes it, the words before the names of its segments, and what to do.
const REASON_ADVICE: [(&str, &str, &str); 6] = [
    (
        "unreachable",
        "Out of reach at",
        "move the work object (or the robot) closer, or change \
         the tool orientation of these points.",
    ),
    (
        "joint-limit",
        "A joint limit stops",
        "try another start configuration (branch search) or \
         rotate the tool about its axis.",
    ),
    (
        "singular",
        "Near a singularity at",
        "tilt the tool a few degrees there, or pick another \
         IK branch; the damped solution deviates from the path.",
    ),
    (
        "joint-jump",
        "Configuration flip at",
        "split the move with an intermediate point or use \
         a joint move there.",
    ),
    (
        "wrist-flip",
        "Wrist flip at",
        "a joint swings far more than the tool turns (the wrist \
         passes near J5 = 0). Tilt the tool a few degrees along the stretch, or turn \
         it about its axis, so that the wrist stays away from the singularity.",
    ),
    (
        "joint-speed",
        "A joint would exceed its velocity limit at",
        "lower the programmed speed \
         there, or move the stretch away from the singularity that makes the joint \
         fast.",
    ),
];

/// The advice for each reason some segment of the path has, naming those segments, in a
/// fixed order; loading the program when the path is feasible.
fn path_steps(path: &PathSummary, steps: &mut Vec<String>) {
    let has = |r: &str| {
        path.rows
            .iter()
            .any(|row| row.reasons.iter().any(|x| x == r))
    };
    let lines = |r: &str| -> String {
        let names: Vec<&str> = path
            .rows
            .iter()
            .filter(|row| row.reasons.iter().any(|x| x == r))
            .map(|row| row.label.as_str())
            .collect();
        names.join(", ")
    };
    for (reason, before, advice) in REASON_ADVICE {
        if has(reason) {
            steps.push(format!("{before} {}: {advice}", lines(reason)));
        }
    }
    if has("deviation") && !has("unreachable") && !has("singular") {
        steps.push(format!(
            "The deviation exceeds the allowed maximum at {}.",
            lines("deviation")
        ));
    }
    if path.feasible {
        steps.push(
            "Load the corrected program, then run it once at reduced speed and check the \
             first points against the part."
                .to_string(),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_steps_name_the_outlier_and_the_unreachable_line() {
        let reg = RegistrationSummary {
            method: "rigid".into(),
            correction: Isometry3::identity(),
            frame_name: "wobj".into(),
            corrected_frame: Isometry3::identity(),
            rms_m: 0.002,
            acceptable_rms_m: 0.0005,
            notations: Vec::new(),
            pairs: vec![PairResidual {
                label: "row 4".into(),
                residual_m: 0.004,
                leave_one_out_m: Some(0.006),
                outlier: true,
            }],
        };
        let input = ReportInput {
            registration: Some(reg),
            path: Some(PathSummary {
                feasible: false,
                within_max_deviation: false,
                samples: 2,
                path_length_m: 0.1,
                max_position_deviation_m: 0.2,
                max_rotation_deviation_rad: 0.0,
                allowed_position_m: 0.001,
                allowed_rotation_rad: 0.01,
                min_manipulability: 0.02,
                w0: 0.01,
                w0_basis: "given".into(),
                stretches: Vec::new(),
                rule: "dls".into(),
                rows: vec![VerdictRow {
                    label: "line 12 (P1 -> P2)".into(),
                    line: Some(12),
                    from: 0,
                    to: 1,
                    start_m: 0.0,
                    end_m: 0.1,
                    feasible: false,
                    reasons: vec!["unreachable".into()],
                    max_position_deviation_m: 0.2,
                    max_rotation_deviation_rad: 0.0,
                    min_manipulability: 0.02,
                    first_problem_m: Some(0.05),
                }],
                singular: vec![],
                changes: vec![],
            }),
            ..ReportInput::default()
        };
        let steps = input.next_steps();
        assert!(
            steps[0].contains("row 4") && steps[0].contains("6.00 mm"),
            "{steps:?}"
        );
        assert!(
            steps.iter().any(|s| s.contains("above the acceptable")),
            "{steps:?}"
        );
        assert!(
            steps.iter().any(|s| s.contains("Out of reach at line 12")),
            "{steps:?}"
        );
        assert!(
            !steps.iter().any(|s| s.contains("Load the corrected")),
            "{steps:?}"
        );
    }

    #[test]
    fn every_reason_of_a_segment_gets_its_advice_in_a_fixed_order() {
        let row = VerdictRow {
            label: "line 7 (P1 -> P2)".into(),
            line: Some(7),
            from: 0,
            to: 1,
            start_m: 0.0,
            end_m: 0.1,
            feasible: false,
            reasons: [
                "joint-speed",
                "wrist-flip",
                "joint-jump",
                "singular",
                "joint-limit",
                "unreachable",
            ]
            .map(String::from)
            .to_vec(),
            max_position_deviation_m: 0.0,
            max_rotation_deviation_rad: 0.0,
            min_manipulability: 0.0,
            first_problem_m: None,
        };
        let input = ReportInput {
            path: Some(PathSummary {
                feasible: false,
                within_max_deviation: false,
                samples: 2,
                path_length_m: 0.1,
                max_position_deviation_m: 0.0,
                max_rotation_deviation_rad: 0.0,
                allowed_position_m: 0.001,
                allowed_rotation_rad: 0.01,
                min_manipulability: 0.0,
                w0: 0.01,
                w0_basis: "given".into(),
                stretches: Vec::new(),
                rule: "dls".into(),
                rows: vec![row],
                singular: vec![],
                changes: vec![],
            }),
            ..ReportInput::default()
        };
        let expected = [
            "Out of reach at line 7 (P1 -> P2): move the work object (or the robot) closer, or change the tool orientation of these points.",
            "A joint limit stops line 7 (P1 -> P2): try another start configuration (branch search) or rotate the tool about its axis.",
            "Near a singularity at line 7 (P1 -> P2): tilt the tool a few degrees there, or pick another IK branch; the damped solution deviates from the path.",
            "Configuration flip at line 7 (P1 -> P2): split the move with an intermediate point or use a joint move there.",
            "Wrist flip at line 7 (P1 -> P2): a joint swings far more than the tool turns (the wrist passes near J5 = 0). Tilt the tool a few degrees along the stretch, or turn it about its axis, so that the wrist stays away from the singularity.",
            "A joint would exceed its velocity limit at line 7 (P1 -> P2): lower the programmed speed there, or move the stretch away from the singularity that makes the joint fast.",
        ];
        assert_eq!(input.next_steps(), expected);
    }
}
