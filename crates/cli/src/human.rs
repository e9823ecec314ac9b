//! The human-readable part of every `regenerate`/`calibrate` output directory: the figures
//! (SVG and PNG, drawn by `robocal-report`), `report.md` and the self-contained
//! `report.html`, added to the same [`OutputSet`] as the CSV files and `report.json`, so
//! the whole directory is still written all or nothing.

use anyhow::{Context, Result};
use robocal_io::OutputSet;
use robocal_kinematics::Robot;
use robocal_pathregen::{Path, Regeneration};
use robocal_report::{
    ControllerPose, FigureData, Figures, PairResidual, PathSummary, RegistrationSummary,
    ReportInput, ToolPoseRow, ToolSummary, WaypointBound, render_html, render_markdown,
};

/// What the report says besides the path: the registration of a `calibrate` run.
pub(crate) struct HumanReport<'a> {
    /// Title of the report and the figures.
    pub title: String,
    /// The command (`regenerate`, `calibrate`).
    pub command: &'a str,
    /// The robot (names, kinds and limits of the joints).
    pub robot: &'a Robot,
    /// The regeneration on the chosen branch.
    pub regen: &'a Regeneration,
    /// The CAD (uncorrected) path in the robot base frame, when known.
    pub cad: Option<&'a Path>,
    /// The tool calibration of a cell's `[tcp]`, for `calibrate`.
    pub tool: Option<ToolSummary>,
    /// The registration, for `calibrate`.
    pub registration: Option<RegistrationSummary>,
    /// Remarks of the run, one paragraph each.
    pub notes: Vec<String>,
    /// The error bar of every waypoint (a calibration's; empty otherwise).
    pub bounds: Vec<WaypointBound>,
    /// The name of every waypoint (a program's `file:line (target)`), `P1..Pn` when `None`.
    pub waypoint_labels: Option<Vec<String>>,
}

/// Adds the figures (`figure-*.svg`, `figure-*.png`), `report.md` and `report.html` to `set`.
///
/// # Errors
/// A figure that cannot be drawn or encoded.
pub(crate) fn add_human_outputs(set: &mut OutputSet, h: &HumanReport<'_>) -> Result<()> {
    let verdict = h.regen.verdict();
    let labels = h.waypoint_labels.as_deref();
    // A figure's axis has little room: its marks name the file without its folders.
    let short: Option<Vec<String>> =
        labels.map(|l| l.iter().map(|s| without_folders(s).to_string()).collect());
    let mut data = FigureData::from_regeneration(
        &h.title,
        h.regen,
        &verdict,
        h.robot,
        h.cad,
        short.as_deref(),
    );
    if h.bounds.len() == data.waypoints.len() {
        data.bounds = h.bounds.clone();
    }
    let figures = Figures::new(&data)
        .render()
        .context("drawing the figures")?;
    for f in &figures {
        let stem = f.kind.file_stem();
        set.add(format!("{stem}.svg"), f.svg.clone());
        if let Some(png) = &f.png {
            set.add_bytes(format!("{stem}.png"), png.clone());
        }
    }
    let input = ReportInput {
        title: h.title.clone(),
        tool: h.tool.clone(),
        command: h.command.to_string(),
        robot: h.robot.name().to_string(),
        registration: h.registration.clone(),
        path: Some({
            let mut path = PathSummary::from_regeneration(h.regen, &verdict, h.cad, None);
            path.set_bounds(&h.bounds);
            match labels {
                Some(l) => path.with_waypoint_labels(l),
                None => path,
            }
        }),
        notes: h.notes.clone(),
    };
    set.add("report.md", render_markdown(&input, &figures));
    set.add("report.html", render_html(&input, &figures));
    Ok(())
}

/// The registration summary of a calibration: how the work object moved (the base-frame
/// correction, nearest rigid motion), the corrected work-object frame and every pair's
/// residual with its leave-one-out residual.
pub(crate) fn registration_summary(
    cal: &robocal::Calibration,
    acceptable_rms_m: f64,
    frame_name: &str,
) -> RegistrationSummary {
    let d = &cal.registration.diagnostics;
    let corrected_frame = *cal.registration.transform.nearest_rigid().0.isometry();
    RegistrationSummary {
        method: cal.registration.method.name().to_string(),
        correction: *cal.base_correction.nearest_rigid().0.isometry(),
        frame_name: frame_name.to_string(),
        corrected_frame,
        rms_m: d.rms_m,
        acceptable_rms_m,
        notations: robocal_programs::notations(&corrected_frame)
            .into_iter()
            .map(|n| ControllerPose {
                controller: n.controller,
                units: n.units,
                text: n.text,
            })
            .collect(),
        pairs: d
            .residual_norms
            .iter()
            .enumerate()
            .map(|(i, &r)| PairResidual {
                label: format!("row {}", i + 1),
                residual_m: r,
                leave_one_out_m: d.leave_one_out_m.get(i).copied().flatten(),
                outlier: d.outliers.contains(&i),
            })
            .collect(),
    }
}

/// The error bars of a calibration's waypoints, for the figures and the report tables.
pub(crate) fn waypoint_bounds(cal: &robocal::Calibration) -> Vec<WaypointBound> {
    cal.assessment
        .uncertainty
        .as_ref()
        .map(|u| {
            u.waypoints
                .iter()
                .map(|b| WaypointBound {
                    position_95_m: b.position_95_m,
                    rotation_95_rad: b.rotation_95_rad,
                    extrapolated: b.extrapolated,
                })
                .collect()
        })
        .unwrap_or_default()
}

/// The tool-axis lines of `report`'s summary as notes of the human report (none when the
/// tool axis is not free).
pub(crate) fn tool_axis_notes(report: &robocal_io::Report) -> Vec<String> {
    report
        .tool_axis_summary()
        .lines()
        .map(|l| l.trim().to_string())
        .filter(|l| !l.is_empty())
        .collect()
}

/// `label` (`dir/prog.src:12 (XP1)`) without the folders of its file name (`prog.src:12 (XP1)`).
fn without_folders(label: &str) -> &str {
    let file_end = label.find(':').unwrap_or(label.len());
    match label[..file_end].rfind(['/', '\\']) {
        Some(i) => &label[i + 1..],
        None => label,
    }
}

/// The tool calibration of a cell's `[tcp]` section in human terms.
pub(crate) fn tool_summary(tool: &robocal::tcp::CellTool) -> ToolSummary {
    let c = &tool.calibration;
    let fit = &c.fit;
    ToolSummary {
        poses: c.source_name.clone(),
        method: fit.method.name().to_string(),
        calibrated: fit.flange_from_tcp,
        stated: tool.stated,
        used: tool.tool(),
        used_name: match tool.used {
            robocal::tcp::ToolSource::Calibrated => "calibrated".into(),
            robocal::tcp::ToolSource::Override => "given".into(),
        },
        uncertainty_95_m: fit.uncertainty_95_m,
        uncertainty_95_rad: fit.uncertainty_95_rad,
        point_base: fit.point_base.coords,
        rms_m: fit.rms_m,
        rows: c
            .lines
            .iter()
            .zip(&c.roles)
            .enumerate()
            .map(|(i, (line, role))| ToolPoseRow {
                label: format!("line {line}"),
                role: role.name().to_string(),
                residual_m: fit.residual_norms_m.get(i).copied().flatten(),
                leave_one_out_m: fit.leave_one_out_m.get(i).copied().flatten(),
                outlier: fit.outliers.contains(&i),
            })
            .collect(),
        warnings: tool.all_warnings(),
    }
}

#[cfg(test)]
mod tests {
    use super::without_folders;

    #[test]
    fn figure_marks_name_the_file_without_its_folders() {
        assert_eq!(
            without_folders("examples/cell/glue.script:12 (p3)"),
            "glue.script:12 (p3)"
        );
        assert_eq!(without_folders("seam.src:27 (XP3)"), "seam.src:27 (XP3)");
        assert_eq!(without_folders("P4"), "P4");
    }
}
