//! `test-1` (section 4.2, Test I), regeneration part: the transformed path of Test I followed
//! point to point (joint moves, as Algorithm 1 does) with `W0 = 0.01`, `mu0 = 0.1`. The thesis
//! gives no start configuration for the tests, so every IK branch of point 1 is tried and the
//! best is taken (feasible first, then the largest minimum `W`). The thesis finds the path
//! feasible ("the initial path and the path execution coincide") with the approach 6 -> 7
//! preserved.
//!
//! Rows: per point, the deviation of the regenerated pose from the desired one (the thesis
//! says 0 for Test I); and the approach segment's length error.

use crate::svg::{figure_deviation, figure_path};
use robocal_kinematics::{builtin, pose::pose_from_xyzrpy};
use robocal_pathregen::{Params, Path, Tag, Waypoint, regenerate_best_branch};

use crate::context::Context;
use crate::report::{Figure, Quantity, Row, Scenario, fmt_num};

/// Scenario id.
pub const ID: &str = "test-1";

/// The regeneration rows of Test I or II.
pub(crate) fn regeneration(
    ctx: &Context,
    id: &str,
    table: &str,
    thesis_ref: &str,
    thesis_claim: &str,
    approximated: &[usize],
    figure_names: [&str; 2],
) -> anyhow::Result<Scenario> {
    let robot = builtin("indy7")?;
    let poses = ctx.poses_si(table)?;
    let params = Params {
        w0: ctx.parameter("4.2", "w0")?,
        mu0: ctx.parameter("4.2", "mu0")?,
        ..Params::default()
    };
    let n = poses.len();
    let path = Path::new(
        poses
            .iter()
            .enumerate()
            .map(|(i, (_, p))| {
                let w = Waypoint::joint(pose_from_xyzrpy(*p));
                if i + 1 == n {
                    w.with_tag(Tag::Approach)
                } else {
                    w
                }
            })
            .collect(),
    );
    let search = regenerate_best_branch(&robot, &path, None, &params)?;
    let regen = &search.chosen;
    let verdict = regen.verdict();
    let mut rows = Vec::new();
    let mut notes = Vec::new();
    for (wp, (row, _)) in verdict.waypoints.iter().zip(&poses) {
        let reasons: Vec<&str> = wp.reasons.iter().map(|r| r.as_str()).collect();
        let note = format!(
            "point {row}: {} ({} mm / {} deg, W = {})",
            if reasons.is_empty() {
                "feasible".to_string()
            } else {
                reasons.join(", ")
            },
            fmt_num(wp.position_deviation_m * 1e3),
            fmt_num(wp.rotation_deviation_rad.to_degrees()),
            fmt_num(wp.manipulability)
        );
        if approximated.contains(row) {
            // The thesis prints no deviation for a point it approximates: the claim is only
            // that the point deviates, which is compared in the diagnosis, not as a number.
            notes.push(format!(
                "{note}: the thesis says this point is approximated, and ours {}",
                if wp.feasible {
                    "is NOT (it is reached): disagreement"
                } else {
                    "deviates as well: agreement"
                }
            ));
            continue;
        }
        notes.push(note.clone());
        rows.push(
            Row::measured(*row, Quantity::Position, wp.position_deviation_m)?.with_diagnosis(note),
        );
    }
    for a in &verdict.approach_segments {
        rows.push(
            Row::measured(a.to + 1, Quantity::Position, a.length_error_m)?.with_diagnosis(format!(
                "approach {} -> {}: length {} mm, length error {} mm, direction error {} deg ({})",
                a.from + 1,
                a.to + 1,
                fmt_num(a.length_m * 1e3),
                fmt_num(a.length_error_m * 1e3),
                fmt_num(a.angle_error_rad.to_degrees()),
                if a.preserved {
                    "preserved"
                } else {
                    "not preserved"
                }
            )),
        );
    }
    let feasible_branches = search.candidates.iter().filter(|c| c.feasible).count();
    let diagnosis = format!(
        "{thesis_claim} Ours (start: best of {} IK branches of point 1, {} of them feasible; chosen start ({}) deg): path {}. {}.",
        search.candidates.len(),
        feasible_branches,
        regen
            .start_joints
            .iter()
            .map(|v| fmt_num(v.to_degrees()))
            .collect::<Vec<_>>()
            .join(", "),
        if verdict.feasible {
            "feasible"
        } else {
            "infeasible"
        },
        notes.join("; ")
    );
    let mut scenario = Scenario::from_rows(id, thesis_ref, diagnosis, rows);
    scenario.figures.push(Figure {
        file_name: figure_names[0].into(),
        caption: format!("{thesis_ref} equivalent: desired vs regenerated path (projections, mm)"),
        content: figure_path(regen, id),
    });
    scenario.figures.push(Figure {
        file_name: figure_names[1].into(),
        caption: format!("{thesis_ref}: deviation along the regenerated path"),
        content: figure_deviation(regen, &format!("{id}: deviation along the path")),
    });
    Ok(scenario)
}

/// Runs the scenario.
///
/// # Errors
/// A missing or malformed fixture.
pub fn run(ctx: &Context) -> anyhow::Result<Scenario> {
    regeneration(
        ctx,
        ID,
        "sec_4_2_test1_real_path",
        "Section 4.2 Test I, Fig 4.6",
        "The thesis: the path has no singular points and the execution coincides with it; approach 6->7 preserved.",
        &[],
        ["fig-4-6.svg", "fig-4-6-deviation.svg"],
    )
}
