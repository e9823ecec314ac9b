//! What every figure is laid out of, decided (cleaned, decimated, ranged) before any backend
//! draws: panels with their lines, bands, horizontal lines and waypoint marks, 3-D views,
//! the grid of cells, and the helpers that range, decimate and label the series.

use plotters::style::{RGBAColor, RGBColor};

use super::{COLUMNS, FigureData};
use crate::clean::{self, Dropped, decimate_columns, drawable};

pub(super) const BLUE_C: RGBColor = RGBColor(31, 119, 180);
pub(super) const RED_C: RGBColor = RGBColor(214, 39, 40);
pub(super) const GREEN_C: RGBColor = RGBColor(44, 160, 44);
pub(super) const GREY_C: RGBColor = RGBColor(90, 90, 90);
pub(super) const ORANGE_C: RGBColor = RGBColor(255, 127, 14);
pub(super) const PURPLE_C: RGBColor = RGBColor(148, 103, 189);
pub(super) const SINGULAR_FILL: RGBAColor = RGBAColor(255, 165, 0, 0.22);
pub(super) const INFEASIBLE_FILL: RGBAColor = RGBAColor(214, 39, 40, 0.18);
pub(super) const LIMIT_FILL: RGBAColor = RGBAColor(214, 39, 40, 0.15);

/// One series of a 2-D panel: drawn as one or more runs (a line is broken between runs).
pub(super) struct Line {
    pub(super) name: String,
    pub(super) color: RGBColor,
    pub(super) runs: Vec<Vec<(f64, f64)>>,
    pub(super) dashed: bool,
    pub(super) width: u32,
    pub(super) markers: bool,
}

/// A shaded rectangle of a panel (a singular or infeasible stretch, a joint limit).
pub(super) struct Band {
    pub(super) x: (f64, f64),
    pub(super) y: (f64, f64),
    pub(super) fill: RGBAColor,
    pub(super) legend: Option<String>,
}

/// A labelled dashed horizontal line across a panel (an allowed maximum, `W0`).
pub(super) struct HLine {
    pub(super) y: f64,
    pub(super) label: String,
    pub(super) color: RGBColor,
}

/// One 2-D plot: ranges, axis labels, everything drawn in it, and whether it has a legend.
pub(super) struct Panel {
    pub(super) title: String,
    pub(super) x_label: String,
    pub(super) y_label: String,
    pub(super) x: (f64, f64),
    pub(super) y: (f64, f64),
    pub(super) lines: Vec<Line>,
    pub(super) bands: Vec<Band>,
    pub(super) hlines: Vec<HLine>,
    pub(super) marks: Vec<(f64, Option<String>)>,
    pub(super) legend: bool,
}

/// Runs of drawable 3-D points (a line is broken between runs).
pub(super) type Runs3d = Vec<Vec<[f64; 3]>>;

/// One path series: name, colour, dashed, width, markers, runs.
pub(super) type PathSeries<'a> = (&'a str, RGBColor, bool, u32, bool, &'a Runs3d);

/// One 3-D view of the path series inside a cube of ranges.
pub(super) struct View3d {
    pub(super) title: String,
    pub(super) range: [(f64, f64); 3],
    pub(super) lines: Vec<(String, RGBColor, bool, Runs3d)>,
}

/// One cell of a figure's grid.
pub(super) enum Cell {
    Plot(Box<Panel>),
    Plot3d(Box<View3d>),
    Empty(String),
}

/// A whole figure: title, caption, height in px and its grid of cells, row by row.
pub(super) struct Layout {
    pub(super) title: String,
    pub(super) caption: String,
    pub(super) height: u32,
    pub(super) rows: usize,
    pub(super) cols: usize,
    pub(super) cells: Vec<Cell>,
}

/// Below this magnitude a tick value is the axis's zero with rounding noise in it (a tick
/// computed as `start + k * step` gives 3.5e-18 instead of 0); no figure plots a quantity this
/// small.
pub(super) const TICK_ZERO: f64 = 1e-12;

/// Tick labels: at most 4 decimals, trailing zeros trimmed, no "-0", rounding noise at zero
/// shown as 0.
pub(super) fn tick(v: &f64) -> String {
    let v = if v.abs() < TICK_ZERO { 0.0 } else { *v };
    let a = v.abs();
    let s = if a != 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{v:.1e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    };
    if s == "-0" { "0".into() } else { s }
}

/// A number for prose: 3 significant digits at most.
pub(super) fn short(v: f64) -> String {
    if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else if v.abs() >= 10.0 {
        format!("{v:.1}")
    } else {
        tick(&((v * 100.0).round() / 100.0))
    }
}

/// A range covering `values` (drawable only) and `extra`, padded by 5 %, never empty.
pub(super) fn range_of(values: impl Iterator<Item = f64>, extra: &[f64]) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values.chain(extra.iter().copied()).filter(|v| drawable(*v)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-9 * (1.0 + lo.abs()) {
        let pad = (lo.abs() * 0.1).max(1e-3);
        return (lo - pad, hi + pad);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// The drawable runs of `y` over `x`, each decimated to `columns` pixel columns of `x_range`.
pub(super) fn along(
    x: &[f64],
    y: &[f64],
    x_range: (f64, f64),
    columns: usize,
    dropped: &mut Dropped,
) -> Vec<Vec<(f64, f64)>> {
    clean::runs_2d(x.iter().copied().zip(y.iter().copied()), dropped)
        .into_iter()
        .map(|run| decimate_columns(&run, x_range.0, x_range.1, columns.clamp(1, COLUMNS)))
        .collect()
}

/// The range of the path-length axis (the drawable samples; 1 mm either side of a point).
pub(super) fn x_range_of(data: &FigureData) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in data.path_length_mm.iter().copied().filter(|v| drawable(*v)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        (0.0, 1.0)
    } else if hi - lo < 1e-6 {
        (lo - 1.0, hi + 1.0)
    } else {
        (lo, hi)
    }
}

/// Intervals along the path, ordered, clipped to `x`, at least 0.2 % of it wide.
pub(super) fn intervals(
    list: &[(f64, f64)],
    x: (f64, f64),
    dropped: &mut Dropped,
) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for &(a, b) in list {
        if !(clean::check(a, dropped) && clean::check(b, dropped)) {
            continue;
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        // an interval of one sample still gets a visible width
        let min_w = (x.1 - x.0) * 0.002;
        let (a, b) = if b - a < min_w {
            ((a + b) / 2.0 - min_w / 2.0, (a + b) / 2.0 + min_w / 2.0)
        } else {
            (a, b)
        };
        let (a, b) = (a.max(x.0), b.min(x.1));
        if a < b {
            out.push((a, b));
        }
    }
    out
}

/// The waypoint ticks within `x`, labelled where a label fits beside the previous one.
pub(super) fn waypoint_marks(
    data: &FigureData,
    x: (f64, f64),
    width_px: f64,
    dropped: &mut Dropped,
) -> Vec<(f64, Option<String>)> {
    // labels at least ~45 px apart; every waypoint still gets its tick
    let min_gap = (x.1 - x.0) * 45.0 / width_px.max(1.0);
    let mut last_label = f64::NEG_INFINITY;
    let mut out = Vec::new();
    for w in &data.waypoints {
        if !clean::check(w.at_mm, dropped) || w.at_mm < x.0 || w.at_mm > x.1 {
            continue;
        }
        let label = if w.at_mm - last_label >= min_gap {
            last_label = w.at_mm;
            Some(w.label.clone())
        } else {
            None
        };
        out.push((w.at_mm, label));
    }
    out
}

/// The bands of the singular and the infeasible stretches, the first of each in the legend.
pub(super) fn shading(
    data: &FigureData,
    x: (f64, f64),
    y: (f64, f64),
    dropped: &mut Dropped,
) -> Vec<Band> {
    let mut bands = Vec::new();
    for (i, iv) in intervals(&data.singular_mm, x, dropped)
        .into_iter()
        .enumerate()
    {
        bands.push(Band {
            x: iv,
            y,
            fill: SINGULAR_FILL,
            legend: (i == 0).then(|| "W < W0 (near singular)".to_string()),
        });
    }
    for (i, iv) in intervals(&data.infeasible_mm, x, dropped)
        .into_iter()
        .enumerate()
    {
        bands.push(Band {
            x: iv,
            y,
            fill: INFEASIBLE_FILL,
            legend: (i == 0).then(|| "infeasible".to_string()),
        });
    }
    bands
}

/// `base` followed by what was left out of the figure (in `unit`), if anything.
pub(super) fn caption_with(base: &str, dropped: &Dropped, unit: &str) -> String {
    let extra = dropped.caption(unit);
    if extra.is_empty() {
        base.to_string()
    } else {
        format!("{base} {extra}")
    }
}

/// A figure title: `what`, after the data's title when there is one.
pub(super) fn title_of(data: &FigureData, what: &str) -> String {
    if data.title.is_empty() {
        what.to_string()
    } else {
        format!("{}: {what}", data.title)
    }
}

#[cfg(test)]
mod tests {
    use super::tick;

    #[test]
    fn tick_labels_show_rounding_noise_at_zero_as_zero() {
        assert_eq!(tick(&3.5e-18), "0");
        assert_eq!(tick(&-2e-17), "0");
        assert_eq!(tick(&0.0125), "0.0125");
        assert_eq!(tick(&2.5e-4), "2.5e-4");
        assert_eq!(tick(&-0.00001), "-1.0e-5");
        assert_eq!(tick(&150.0), "150");
    }
}
