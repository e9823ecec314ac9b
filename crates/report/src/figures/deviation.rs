//! The deviation figure: position (mm) and rotation (deg) deviation of the regenerated path
//! along the desired path, with the allowed maximum, the singular and infeasible stretches
//! and the waypoints.

use plotters::style::RGBColor;

use super::FigureData;
use super::layout::{
    BLUE_C, Cell, HLine, Layout, Line, PURPLE_C, Panel, RED_C, along, caption_with, range_of,
    shading, short, tick, title_of, waypoint_marks, x_range_of,
};
use crate::clean::{self, Dropped};

/// Deviation axes end at this multiple of the allowed maximum.
const DEVIATION_CLIP: f64 = 20.0;

/// One panel of the deviation figure: what it shows and the allowed maximum.
struct DeviationPart<'a> {
    /// Panel title, also the series name.
    title: &'static str,
    /// The y axis label, with its unit.
    y_label: &'static str,
    /// The deviation at every sample, in `unit`.
    values: &'a [f64],
    /// The allowed maximum, in `unit`.
    allowed: f64,
    /// Colour of the series.
    color: RGBColor,
    /// Display unit (`mm`, `deg`).
    unit: &'static str,
}

/// What every panel of one figure shares: the data, the path-length range and the plot
/// width in px.
struct Along<'a> {
    data: &'a FigureData,
    x: (f64, f64),
    plot_w: f64,
}

/// The deviation figure of `data`, `width` px wide: position above rotation.
pub(super) fn deviation_layout(data: &FigureData, width: u32) -> Layout {
    let mut dropped = Dropped::default();
    let along_path = Along {
        data,
        x: x_range_of(data),
        plot_w: width as f64 - 130.0,
    };
    let parts = [
        DeviationPart {
            title: "position deviation",
            y_label: "position deviation (mm)",
            values: &data.position_deviation_mm,
            allowed: data.allowed_position_mm,
            color: BLUE_C,
            unit: "mm",
        },
        DeviationPart {
            title: "rotation deviation",
            y_label: "rotation deviation (deg)",
            values: &data.rotation_deviation_deg,
            allowed: data.allowed_rotation_deg,
            color: PURPLE_C,
            unit: "deg",
        },
    ];
    let mut notes = Vec::new();
    let cells = parts
        .iter()
        .map(|part| deviation_panel(&along_path, part, &mut dropped, &mut notes))
        .collect();
    let base = "Along the desired path, mm. Shaded: orange W < W0 (near a singularity), red infeasible \
                samples; ticks at the bottom: waypoints.";
    let base = if notes.is_empty() {
        base.to_string()
    } else {
        format!("{base} {}", notes.join(" "))
    };
    Layout {
        title: title_of(data, "deviation of the regenerated path"),
        caption: caption_with(&base, &dropped, "mm or deg"),
        height: 2 * 340 + 90,
        rows: 2,
        cols: 1,
        cells,
    }
}

/// The panel of one deviation: the series clipped at [`DEVIATION_CLIP`] times the allowed
/// maximum (a note for the caption goes to `notes` when it is), the allowed maximum as a
/// line, the stretches shaded and the waypoints ticked.
fn deviation_panel(
    along_path: &Along,
    part: &DeviationPart,
    dropped: &mut Dropped,
    notes: &mut Vec<String>,
) -> Cell {
    let Along { data, x, plot_w } = *along_path;
    let DeviationPart {
        title,
        y_label,
        values,
        allowed,
        color,
        unit,
    } = *part;
    let mut runs = along(&data.path_length_mm, values, x, plot_w as usize, dropped);
    let allowed_ok = clean::check(allowed, dropped);
    // Far beyond the allowed maximum the exact value does not matter, and a linear axis
    // up to it would flatten the allowed band to nothing: clip at 20 times the maximum.
    let data_max = runs.iter().flatten().map(|p| p.1).fold(0.0, f64::max);
    let cap = if allowed_ok && allowed > 0.0 {
        allowed * DEVIATION_CLIP
    } else {
        f64::INFINITY
    };
    if data_max > cap {
        for p in runs.iter_mut().flatten() {
            p.1 = p.1.min(cap);
        }
        notes.push(format!(
            "The {title} above {} {unit} (up to {} {unit}) is drawn at the top edge.",
            tick(&cap),
            short(data_max)
        ));
    }
    let extra: Vec<f64> = if allowed_ok {
        vec![0.0, allowed * 1.15]
    } else {
        vec![0.0]
    };
    let y = range_of(runs.iter().flatten().map(|p| p.1), &extra);
    // room above the data for the legend
    let y = (
        y.0.min(0.0).max(-(y.1 - y.0) * 0.02),
        y.1 + (y.1 - y.0) * 0.25,
    );
    let bands = shading(data, x, y, dropped);
    let marks = waypoint_marks(data, x, plot_w, dropped);
    Cell::Plot(Box::new(Panel {
        title: title.to_string(),
        x_label: "path length (mm)".into(),
        y_label: y_label.into(),
        x,
        y,
        lines: vec![Line {
            name: title.to_string(),
            color,
            runs,
            dashed: false,
            width: 2,
            markers: false,
        }],
        bands,
        hlines: if allowed_ok {
            vec![HLine {
                y: allowed,
                label: format!("allowed maximum {} {unit}", tick(&allowed)),
                color: RED_C,
            }]
        } else {
            vec![]
        },
        marks,
        legend: true,
    }))
}
