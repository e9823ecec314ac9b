//! The uncertainty figure: the 95 % position and rotation bound of every corrected waypoint
//! along the path, extrapolated waypoints marked.

use plotters::style::RGBColor;

use super::FigureData;
use super::layout::{
    BLUE_C, Cell, Layout, Line, PURPLE_C, Panel, RED_C, caption_with, range_of, title_of,
    waypoint_marks, x_range_of,
};
use crate::clean::{self, Dropped};

/// One panel of the uncertainty figure: title, y label, the value drawn (display unit), colour.
type BoundPart = (
    &'static str,
    &'static str,
    fn(&crate::model::WaypointBound) -> f64,
    RGBColor,
);

/// The uncertainty figure of `data`, `width` px wide: position above rotation bound.
pub(super) fn uncertainty_layout(data: &FigureData, width: u32) -> Layout {
    let mut dropped = Dropped::default();
    let x = x_range_of(data);
    let plot_w = width as f64 - 130.0;
    let mut cells = Vec::new();
    let parts: [BoundPart; 2] = [
        (
            "position bound (95 %)",
            "position bound (mm)",
            |b| b.position_95_m * 1e3,
            BLUE_C,
        ),
        (
            "rotation bound (95 %)",
            "rotation bound (deg)",
            |b| b.rotation_95_rad.to_degrees(),
            PURPLE_C,
        ),
    ];
    for (title, y_label, value, color) in parts {
        let points = |extrapolated: Option<bool>, dropped: &mut Dropped| -> Vec<(f64, f64)> {
            data.waypoints
                .iter()
                .zip(&data.bounds)
                .filter(|(_, b)| extrapolated.is_none_or(|e| b.extrapolated == e))
                .map(|(w, b)| (w.at_mm, value(b)))
                .filter(|&(a, v)| clean::check(a, dropped) && clean::check(v, dropped))
                .collect()
        };
        let all = points(None, &mut dropped);
        let outside = points(Some(true), &mut Dropped::default());
        let y = range_of(all.iter().map(|p| p.1), &[0.0]);
        let y = (y.0.min(0.0), y.1 + (y.1 - y.0) * 0.25);
        let mut lines = vec![Line {
            name: format!("{title} per waypoint"),
            color,
            runs: vec![all],
            dashed: false,
            width: 2,
            markers: true,
        }];
        if !outside.is_empty() {
            lines.push(Line {
                name: "extrapolated (outside the measured region)".into(),
                color: RED_C,
                runs: outside.into_iter().map(|p| vec![p]).collect(),
                dashed: false,
                width: 2,
                markers: true,
            });
        }
        cells.push(Cell::Plot(Box::new(Panel {
            title: title.to_string(),
            x_label: "path length (mm)".into(),
            y_label: y_label.into(),
            x,
            y,
            lines,
            bands: Vec::new(),
            hlines: Vec::new(),
            marks: waypoint_marks(data, x, plot_w, &mut dropped),
            legend: true,
        })));
    }
    let base = "Error bars of the corrected waypoints along the path: the radius within which each \
                lies, with 95 % probability, of where it belongs on the real work object (from the \
                noise of the measured points; the robot's own accuracy is not included). Red: \
                waypoints outside the region of the measured points, whose correction is \
                extrapolated.";
    Layout {
        title: title_of(data, "error bars of the corrected waypoints"),
        caption: caption_with(base, &dropped, "mm or deg"),
        height: 2 * 340 + 90,
        rows: 2,
        cols: 1,
        cells,
    }
}
