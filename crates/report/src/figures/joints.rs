//! The joints figure: every joint of the regenerated path along the desired path, beyond its
//! limits shaded, waypoints ticked.

use super::layout::{
    BLUE_C, Band, Cell, GREEN_C, GREY_C, LIMIT_FILL, Layout, Line, ORANGE_C, PURPLE_C, Panel,
    RED_C, along, caption_with, range_of, tick, title_of, waypoint_marks, x_range_of,
};
use super::{FigureData, JointTrace};
use crate::clean::{Dropped, drawable};

/// The joints figure of `data`, `width` px wide: one panel per joint, two columns when
/// there is more than one joint.
pub(super) fn joints_layout(data: &FigureData, width: u32) -> Layout {
    let mut dropped = Dropped::default();
    let x = x_range_of(data);
    let cols = if data.joints.len() > 1 { 2 } else { 1 };
    let rows = data.joints.len().div_ceil(cols).max(1);
    let plot_w = width as f64 / cols as f64 - 120.0;
    let palette = [BLUE_C, ORANGE_C, GREEN_C, RED_C, PURPLE_C, GREY_C];
    let mut cells = Vec::new();
    for (i, j) in data.joints.iter().enumerate() {
        let color = palette[i % palette.len()];
        cells.push(joint_panel(data, j, color, (x, plot_w), &mut dropped));
    }
    if cells.is_empty() {
        cells.push(Cell::Empty("no joints".into()));
    }
    let base = "Joint values of the regenerated path along the desired path (mm); shaded red: beyond \
                the joint's limits; ticks at the bottom: waypoints.";
    Layout {
        title: title_of(data, "joints"),
        caption: caption_with(base, &dropped, "deg or mm"),
        height: rows as u32 * 260 + 90,
        rows,
        cols,
        cells,
    }
}

/// The panel of joint `j` in `color` over the path-length range `x`, `plot_w` px wide: its
/// values, the region beyond each finite limit shaded, the limits in the title.
fn joint_panel(
    data: &FigureData,
    j: &JointTrace,
    color: plotters::style::RGBColor,
    (x, plot_w): ((f64, f64), f64),
    dropped: &mut Dropped,
) -> Cell {
    let runs = along(&data.path_length_mm, &j.values, x, plot_w as usize, dropped);
    let limits: Vec<f64> = [j.lower, j.upper]
        .into_iter()
        .filter(|v| drawable(*v))
        .collect();
    let y = range_of(runs.iter().flatten().map(|p| p.1), &limits);
    let bands = limit_bands(j, x, y);
    let limit_note = if limits.len() == 2 {
        format!(
            "limits {} .. {} {}",
            tick(&j.lower),
            tick(&j.upper),
            j.unit.as_str()
        )
    } else {
        "no finite limits".to_string()
    };
    Cell::Plot(Box::new(Panel {
        title: format!("{} ({limit_note})", j.name),
        x_label: "path length (mm)".into(),
        y_label: format!("{} ({})", j.name, j.unit.as_str()),
        x,
        y,
        lines: vec![Line {
            name: j.name.clone(),
            color,
            runs,
            dashed: false,
            width: 2,
            markers: false,
        }],
        bands,
        hlines: vec![],
        marks: waypoint_marks(data, x, plot_w, dropped),
        legend: false,
    }))
}

/// The bands beyond joint `j`'s upper and lower limit within the panel's ranges `x`, `y`
/// (only the first named in a legend).
fn limit_bands(j: &JointTrace, x: (f64, f64), y: (f64, f64)) -> Vec<Band> {
    let mut bands = Vec::new();
    if drawable(j.upper) && j.upper < y.1 {
        bands.push(Band {
            x,
            y: (j.upper, y.1),
            fill: LIMIT_FILL,
            legend: Some("beyond the joint limit".into()),
        });
    }
    if drawable(j.lower) && j.lower > y.0 {
        let first = bands.is_empty();
        bands.push(Band {
            x,
            y: (y.0, j.lower),
            fill: LIMIT_FILL,
            legend: first.then(|| "beyond the joint limit".into()),
        });
    }
    bands
}
