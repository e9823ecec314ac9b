//! The manipulability figure: `W` of the regenerated joints along the desired path with the
//! `W0` line and the singular and infeasible stretches.

use super::FigureData;
use super::layout::{
    Cell, GREEN_C, HLine, Layout, Line, Panel, RED_C, along, caption_with, range_of, shading, tick,
    title_of, waypoint_marks, x_range_of,
};
use crate::clean::{self, Dropped};

/// The manipulability figure of `data`, `width` px wide: one panel.
pub(super) fn manipulability_layout(data: &FigureData, width: u32) -> Layout {
    let mut dropped = Dropped::default();
    let x = x_range_of(data);
    let runs = along(
        &data.path_length_mm,
        &data.manipulability,
        x,
        width as usize - 130,
        &mut dropped,
    );
    let w0_ok = clean::check(data.w0, &mut dropped);
    let extra: Vec<f64> = if w0_ok {
        vec![0.0, data.w0 * 1.2]
    } else {
        vec![0.0]
    };
    let y = range_of(runs.iter().flatten().map(|p| p.1), &extra);
    // room above the data for the legend
    let y = (y.0.max(-(y.1 - y.0) * 0.02), y.1 + (y.1 - y.0) * 0.3);
    let bands = shading(data, x, y, &mut dropped);
    let marks = waypoint_marks(data, x, width as f64 - 130.0, &mut dropped);
    let panel = Panel {
        title: "manipulability W = sqrt(det(J J^T))".into(),
        x_label: "path length (mm)".into(),
        y_label: "W".into(),
        x,
        y,
        lines: vec![Line {
            name: "W".into(),
            color: GREEN_C,
            runs,
            dashed: false,
            width: 2,
            markers: false,
        }],
        bands,
        hlines: if w0_ok {
            vec![HLine {
                y: data.w0,
                label: format!("W0 = {} (damping starts below)", tick(&data.w0)),
                color: RED_C,
            }]
        } else {
            vec![]
        },
        marks,
        legend: true,
    };
    let base = "Yoshikawa manipulability of the regenerated joints along the desired path (mm); \
                the solver damps its steps where W < W0.";
    Layout {
        title: title_of(data, "manipulability"),
        caption: caption_with(base, &dropped, "(W)"),
        height: 470,
        rows: 1,
        cols: 1,
        cells: vec![Cell::Plot(Box::new(panel))],
    }
}
