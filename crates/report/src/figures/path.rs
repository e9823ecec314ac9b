//! The path figure: CAD waypoints, corrected and regenerated path in the XY, XZ and YZ
//! projections (one mm as long on both axes) and a 3-D view, robot base frame, mm.

use super::FigureData;
use super::layout::{
    BLUE_C, Cell, GREY_C, Layout, Line, Panel, PathSeries, RED_C, Runs3d, View3d, caption_with,
    range_of, title_of,
};
use crate::clean::{self, Dropped, decimate_polyline};

/// The three projections: the axes drawn across and up, and the panel title.
const PROJECTIONS: [(usize, usize, &str); 3] = [
    (0, 1, "XY (top view)"),
    (0, 2, "XZ (front view)"),
    (1, 2, "YZ (side view)"),
];

/// Scales a projection's ranges so one mm is as long on both axes.
fn equal_aspect(x: (f64, f64), y: (f64, f64), px: (f64, f64)) -> ((f64, f64), (f64, f64)) {
    let sx = (x.1 - x.0) / px.0;
    let sy = (y.1 - y.0) / px.1;
    let s = sx.max(sy);
    let cx = (x.0 + x.1) / 2.0;
    let cy = (y.0 + y.1) / 2.0;
    (
        (cx - s * px.0 / 2.0, cx + s * px.0 / 2.0),
        (cy - s * px.1 / 2.0, cy + s * px.1 / 2.0),
    )
}

/// The path figure of `data`, `width` px wide: three projections and the 3-D view.
pub(super) fn path_layout(data: &FigureData, width: u32) -> Layout {
    let mut dropped = Dropped::default();
    let cad = clean::runs_3d(data.cad_mm.iter().copied(), &mut dropped);
    let corrected = clean::runs_3d(data.corrected_mm.iter().copied(), &mut dropped);
    let regenerated = clean::runs_3d(data.regenerated_mm.iter().copied(), &mut dropped);
    let range = range_3d([&cad, &corrected, &regenerated]);
    let diag = range
        .iter()
        .map(|r| (r.1 - r.0).powi(2))
        .sum::<f64>()
        .sqrt();
    // a panel is about 500 px across the data: diag / 1500 is below a pixel
    let tol = diag / 1500.0;
    let decimate = |runs: &Vec<Vec<[f64; 3]>>| -> Vec<Vec<[f64; 3]>> {
        runs.iter()
            .map(|r| decimate_polyline(r, 300, tol))
            .collect()
    };
    // the CAD series is its waypoints only: already short
    let corrected = decimate(&corrected);
    let regenerated = decimate(&regenerated);
    let series: [PathSeries; 3] = [
        ("CAD waypoints", GREY_C, true, 1, true, &cad),
        ("corrected path", BLUE_C, false, 3, false, &corrected),
        ("regenerated path", RED_C, false, 1, false, &regenerated),
    ];
    let cols = 2usize;
    let cell_w = width as f64 / cols as f64;
    let cell_h = cell_w * 0.9;
    let plot_px = (cell_w - 110.0, cell_h - 110.0);
    let mut cells: Vec<Cell> = PROJECTIONS
        .iter()
        .map(|&(a, b, label)| projection_panel(&series, &range, (a, b), label, plot_px))
        .collect();
    cells.push(view_3d(&series, &range));
    let base = "Robot base frame, mm. Corrected path: the desired path after the registration; \
                regenerated path: where the regenerated joints put the tool.";
    Layout {
        title: title_of(data, "path (robot base frame, mm)"),
        caption: caption_with(base, &dropped, "mm"),
        height: (cell_h * 2.0 + 90.0) as u32,
        rows: 2,
        cols,
        cells,
    }
}

/// The range of each coordinate over every point of the series, padded (see [`range_of`]).
fn range_3d(series: [&Runs3d; 3]) -> [(f64, f64); 3] {
    let [cad, corrected, regenerated] = series;
    let all = || {
        cad.iter()
            .chain(corrected)
            .chain(regenerated)
            .flat_map(|r| r.iter().copied())
    };
    [0, 1, 2].map(|a| range_of(all().map(|p| p[a]), &[]))
}

/// The panel of one projection: coordinate `a` across, `b` up (0 = X, 1 = Y, 2 = Z), the
/// ranges widened to `plot_px` at equal scale; the top view carries the legend.
fn projection_panel(
    series: &[PathSeries; 3],
    range: &[(f64, f64); 3],
    (a, b): (usize, usize),
    label: &str,
    plot_px: (f64, f64),
) -> Cell {
    let names = ["X", "Y", "Z"];
    let (xr, yr) = equal_aspect(range[a], range[b], plot_px);
    let lines = series
        .iter()
        .filter(|s| !s.5.is_empty())
        .map(|&(name, color, dashed, width, markers, runs)| Line {
            name: name.to_string(),
            color,
            runs: runs
                .iter()
                .map(|r| r.iter().map(|p| (p[a], p[b])).collect())
                .collect(),
            dashed,
            width,
            markers,
        })
        .collect();
    Cell::Plot(Box::new(Panel {
        title: label.to_string(),
        x_label: format!("{} (mm)", names[a]),
        y_label: format!("{} (mm)", names[b]),
        x: xr,
        y: yr,
        lines,
        bands: vec![],
        hlines: vec![],
        marks: vec![],
        legend: a == 0 && b == 1,
    }))
}

/// The 3-D view (Z up) of the series, in a cube around the data so that it is not
/// distorted.
fn view_3d(series: &[PathSeries; 3], range: &[(f64, f64); 3]) -> Cell {
    let half = range.iter().map(|r| (r.1 - r.0) / 2.0).fold(0.0, f64::max);
    let cube = range.map(|r| ((r.0 + r.1) / 2.0 - half, (r.0 + r.1) / 2.0 + half));
    Cell::Plot3d(Box::new(View3d {
        title: "3-D view (Z up)".into(),
        range: cube,
        lines: series
            .iter()
            .filter(|s| !s.5.is_empty())
            .map(|&(name, color, dashed, _, _, runs)| {
                (name.to_string(), color, dashed, runs.clone())
            })
            .collect(),
    }))
}
