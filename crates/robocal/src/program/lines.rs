//! The verdicts of a program per line: a check's waypoint and segment verdicts folded into
//! one verdict per motion ([`line_verdicts`]), their terminal table ([`line_table`]), and a
//! correction's verdicts as JSON ([`verdicts_json`]).

use robocal_io::Report;
use robocal_pathregen::{Reason, Regeneration};
use robocal_programs::Corrected;

use super::{MotionRef, ProgramPath};

/// The verdict of one program line.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LineVerdict {
    /// The motion (file, line, pendant line, target name).
    #[serde(flatten)]
    pub motion: MotionRef,
    /// Index of the waypoint at the motion's end (in the path's waypoints, `regenerated_path.csv`
    /// and `report.json` `waypoints`).
    pub waypoint: usize,
    /// Path length at the motion's end point, mm.
    pub at_mm: f64,
    /// Every sample of the motion is feasible.
    pub feasible: bool,
    /// Why not (`unreachable`, `singular`, ...).
    pub reasons: Vec<&'static str>,
    /// Largest position deviation in the motion, mm.
    pub max_position_deviation_mm: f64,
    /// The 95 % position bound of the corrected end point, mm (a calibration's; `None` in a
    /// check without one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uncertainty_95_mm: Option<f64>,
    /// The end point lies outside the region of the measured points.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub extrapolated: Option<bool>,
}

/// Folds a report's waypoint and segment verdicts into one verdict per motion of `path`;
/// `regen` (the regeneration the report is of) gives the distances along the path.
pub fn line_verdicts(
    report: &Report,
    regen: &Regeneration,
    path: &ProgramPath,
) -> Vec<LineVerdict> {
    let mut out: Vec<LineVerdict> = path
        .motions
        .iter()
        .zip(path.end_waypoints())
        .map(|(m, waypoint)| LineVerdict {
            motion: m.clone(),
            waypoint,
            at_mm: 0.0,
            feasible: true,
            reasons: Vec::new(),
            max_position_deviation_mm: 0.0,
            uncertainty_95_mm: report
                .waypoints
                .get(waypoint)
                .and_then(|w| w.uncertainty_95_m)
                .map(|b| b * 1e3),
            extrapolated: report.waypoints.get(waypoint).and_then(|w| w.extrapolated),
        })
        .collect();
    let mut add = |w: usize, feasible: bool, reasons: &[Reason], dev: f64| {
        if let Some(v) = path.waypoint_motion.get(w).and_then(|&m| out.get_mut(m)) {
            v.feasible &= feasible;
            for r in reasons {
                if !v.reasons.contains(&r.as_str()) {
                    v.reasons.push(r.as_str());
                }
            }
            v.max_position_deviation_mm = v.max_position_deviation_mm.max(dev * 1e3);
        }
    };
    for w in &report.waypoints {
        add(w.index, w.feasible, &w.reasons, w.position_deviation_m);
    }
    for s in &report.segments {
        add(s.to, s.feasible, &s.reasons, s.max_position_deviation_m);
    }
    for (v, w) in out.iter_mut().zip(path.end_waypoints()) {
        if let Some(s) = regen
            .waypoint_samples
            .get(w)
            .and_then(|&k| regen.samples.get(k))
        {
            v.at_mm = s.path_length_m * 1e3;
        }
    }
    out
}

/// The per-line table of a program check: one row per motion, named by its line, pendant
/// line and target, with the distance along the path.
pub fn line_table(lines: &[LineVerdict]) -> String {
    let mut out = String::from(
        "per program line (at: distance along the path; deviation of the regenerated path and \
         the 95 % bound of the corrected target, where known, mm):\n",
    );
    for l in lines {
        let verdict = if l.feasible {
            "feasible".to_string()
        } else {
            format!("NOT FEASIBLE ({})", l.reasons.join(", "))
        };
        let bound = match (l.uncertainty_95_mm, l.extrapolated) {
            (Some(b), Some(true)) => format!("  95 % bound {b:.3} (extrapolated)"),
            (Some(b), _) => format!("  95 % bound {b:.3}"),
            (None, _) => String::new(),
        };
        out.push_str(&format!(
            "  {} {:<9} at {:.1} mm: {verdict}  max deviation {:.3}{bound}\n",
            l.motion.label(),
            l.motion.kind,
            l.at_mm,
            l.max_position_deviation_mm
        ));
    }
    out
}

/// The verdicts of a correction as `report.json` (`program`), `program transform --json` and
/// Python give them: `work_object`, `fully_corrected`, `verdict_counts` (every verdict with
/// its count) and `motions` (one entry per motion in file order: `line`, `file`, `name`,
/// `frame`, `kind`, `verdict`, `reason`, ...).
pub fn verdicts_json(corrected: &Corrected) -> serde_json::Value {
    let counts: serde_json::Map<String, serde_json::Value> = robocal_programs::Verdict::ALL
        .iter()
        .map(|v| (v.as_str().to_string(), corrected.count(*v).into()))
        .collect();
    serde_json::json!({
        "work_object": corrected.work_object,
        "fully_corrected": corrected.fully_corrected(),
        "verdict_counts": counts,
        "motions": corrected.motions,
    })
}
