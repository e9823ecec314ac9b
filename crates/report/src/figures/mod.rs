//! The figures of one run, drawn with `plotters` into in-memory SVG text and PNG bytes.
//!
//! [`FigureData`] holds the series in display units (mm along the path, mm, deg, `W`), in
//! the robot base frame; [`FigureData::from_regeneration`] fills it from a path
//! regeneration. [`Figures`] draws:
//!
//! | [`FigureKind`] | file stem | content |
//! |---|---|---|
//! | `Path` | `figure-path` | CAD, corrected and regenerated path: XY, XZ, YZ and a 3-D view |
//! | `Deviation` | `figure-deviation` | position (mm) and rotation (deg) deviation along the path, allowed maximum, singular / infeasible intervals, waypoints |
//! | `Joints` | `figure-joints` | every joint along the path with its limits shaded |
//! | `Manipulability` | `figure-manipulability` | `W` along the path with the `W0` line |
//!
//! Every value passes through [`crate::clean`] first: nothing non-finite or beyond
//! [`crate::clean::MAX_DRAWABLE`] reaches the plotting library (the caption says what was
//! left out), and long series are decimated to a bounded number of points per pixel
//! column. Text is laid out with the embedded DejaVu Sans font, so the PNG needs no system
//! fonts; the same input gives the same bytes.

use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, RGBAColor};

use robocal_kinematics::{JointKind, Robot};
use robocal_pathregen::{Path, Regeneration, Verdict, sample_reasons};

use crate::clean::{self, Dropped, decimate_columns, decimate_polyline, drawable};
use crate::error::{ReportError, Result};

/// DejaVu Sans (Bitstream Vera licence, see `assets/DejaVuSans-LICENSE.txt`).
static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

/// Deviation axes end at this multiple of the allowed maximum.
const DEVIATION_CLIP: f64 = 20.0;

/// Most pixel columns a series along the path is reduced to (its plot width in px, at most this).
const COLUMNS: usize = 1000;

fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok { Ok(()) } else { Err(ReportError::Font) }
}

/// The unit a joint is drawn in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointUnit {
    /// Revolute joint, degrees.
    Deg,
    /// Prismatic joint, millimetres.
    Mm,
}

impl JointUnit {
    fn as_str(self) -> &'static str {
        match self {
            JointUnit::Deg => "deg",
            JointUnit::Mm => "mm",
        }
    }
}

/// One joint's values along the path, in its display unit.
#[derive(Debug, Clone, PartialEq)]
pub struct JointTrace {
    /// Joint name as the robot model names it.
    pub name: String,
    /// Display unit of `values`, `lower`, `upper`.
    pub unit: JointUnit,
    /// One value per sample.
    pub values: Vec<f64>,
    /// Lower limit (`-inf` when unlimited).
    pub lower: f64,
    /// Upper limit (`+inf` when unlimited).
    pub upper: f64,
}

/// A waypoint marked on the path-length axis.
#[derive(Debug, Clone, PartialEq)]
pub struct WaypointMark {
    /// Label drawn at the mark (e.g. `P3` or `line 12`).
    pub label: String,
    /// Where along the path, mm.
    pub at_mm: f64,
}

/// Everything the figures draw, in display units and the robot base frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FigureData {
    /// Title prefix of every figure (e.g. the program or cell name).
    pub title: String,
    /// Path length at every sample, mm (the x axis of the figures along the path).
    pub path_length_mm: Vec<f64>,
    /// The CAD (uncorrected) waypoint positions, mm; may be empty.
    pub cad_mm: Vec<[f64; 3]>,
    /// The corrected (desired) path at every sample, mm.
    pub corrected_mm: Vec<[f64; 3]>,
    /// The regenerated (achieved) path at every sample, mm.
    pub regenerated_mm: Vec<[f64; 3]>,
    /// The waypoints along the path.
    pub waypoints: Vec<WaypointMark>,
    /// Position deviation at every sample, mm.
    pub position_deviation_mm: Vec<f64>,
    /// Rotation deviation at every sample, deg.
    pub rotation_deviation_deg: Vec<f64>,
    /// Allowed maximum position deviation, mm.
    pub allowed_position_mm: f64,
    /// Allowed maximum rotation deviation, deg.
    pub allowed_rotation_deg: f64,
    /// Intervals `[start, end]` along the path (mm) where `W < W0`.
    pub singular_mm: Vec<(f64, f64)>,
    /// Intervals `[start, end]` along the path (mm) whose samples are not feasible.
    pub infeasible_mm: Vec<(f64, f64)>,
    /// The joints.
    pub joints: Vec<JointTrace>,
    /// Manipulability `W` at every sample.
    pub manipulability: Vec<f64>,
    /// The damping threshold `W0`.
    pub w0: f64,
    /// The error bar of each waypoint (one per entry of `waypoints`; empty: no uncertainty
    /// figure), SI.
    pub bounds: Vec<crate::model::WaypointBound>,
}

impl FigureData {
    /// The figure data of a regeneration: `robot` gives the joint names, kinds and limits,
    /// `cad` the uncorrected path (if any), `waypoint_labels` the label of each waypoint
    /// (`P1`, `P2`, ... when `None`).
    pub fn from_regeneration(
        title: &str,
        regen: &Regeneration,
        verdict: &Verdict,
        robot: &Robot,
        cad: Option<&Path>,
        waypoint_labels: Option<&[String]>,
    ) -> FigureData {
        let mm = |v: &nalgebra::Vector3<f64>| [v.x * 1e3, v.y * 1e3, v.z * 1e3];
        let samples = &regen.samples;
        let path_length_mm: Vec<f64> = samples.iter().map(|s| s.path_length_m * 1e3).collect();
        let waypoints = regen
            .waypoint_samples
            .iter()
            .enumerate()
            .filter_map(|(i, &k)| {
                let s = samples.get(k)?;
                let label = waypoint_labels
                    .and_then(|l| l.get(i).cloned())
                    .unwrap_or_else(|| format!("P{}", i + 1));
                Some(WaypointMark {
                    label,
                    at_mm: s.path_length_m * 1e3,
                })
            })
            .collect();
        let mut infeasible_mm: Vec<(f64, f64)> = Vec::new();
        let mut open: Option<(f64, f64)> = None;
        for (k, s) in samples.iter().enumerate() {
            let bad = !sample_reasons(s, &regen.params, k == 0).is_empty();
            let x = s.path_length_m * 1e3;
            match (&mut open, bad) {
                (Some(run), true) => run.1 = x,
                (None, true) => open = Some((x, x)),
                (Some(run), false) => {
                    infeasible_mm.push(*run);
                    open = None;
                }
                (None, false) => {}
            }
        }
        infeasible_mm.extend(open);
        let joints = robot
            .joints()
            .iter()
            .enumerate()
            .map(|(i, j)| {
                let (unit, f) = match j.kind {
                    JointKind::Revolute => (JointUnit::Deg, 180.0 / std::f64::consts::PI),
                    JointKind::Prismatic => (JointUnit::Mm, 1e3),
                };
                JointTrace {
                    name: j.name.clone(),
                    unit,
                    values: (0..samples.len())
                        .map(|k| {
                            regen
                                .joints
                                .get(k * regen.n_joints + i)
                                .map_or(f64::NAN, |v| v * f)
                        })
                        .collect(),
                    lower: j.limits.lower * f,
                    upper: j.limits.upper * f,
                }
            })
            .collect();
        FigureData {
            title: title.to_string(),
            path_length_mm,
            cad_mm: cad
                .map(|p| {
                    p.waypoints
                        .iter()
                        .map(|w| mm(&w.pose.translation.vector))
                        .collect()
                })
                .unwrap_or_default(),
            corrected_mm: samples
                .iter()
                .map(|s| mm(&s.desired.translation.vector))
                .collect(),
            regenerated_mm: samples
                .iter()
                .map(|s| mm(&s.achieved.translation.vector))
                .collect(),
            waypoints,
            position_deviation_mm: samples
                .iter()
                .map(|s| s.position_deviation_m * 1e3)
                .collect(),
            rotation_deviation_deg: samples
                .iter()
                .map(|s| s.rotation_deviation_rad.to_degrees())
                .collect(),
            allowed_position_mm: regen.params.max_deviation_position_m * 1e3,
            allowed_rotation_deg: regen.params.max_deviation_rotation_rad.to_degrees(),
            singular_mm: verdict
                .singular_regions
                .iter()
                .map(|r| (r.start_m * 1e3, r.end_m * 1e3))
                .collect(),
            infeasible_mm,
            joints,
            manipulability: samples.iter().map(|s| s.manipulability).collect(),
            w0: regen.params.w0,
            bounds: Vec::new(),
        }
    }

    fn check_lengths(&self) -> Result<()> {
        let n = self.path_length_mm.len();
        let series: [(&'static str, usize); 5] = [
            ("corrected_mm", self.corrected_mm.len()),
            ("regenerated_mm", self.regenerated_mm.len()),
            ("position_deviation_mm", self.position_deviation_mm.len()),
            ("rotation_deviation_deg", self.rotation_deviation_deg.len()),
            ("manipulability", self.manipulability.len()),
        ];
        for (field, len) in series {
            if len != n && len != 0 {
                return Err(ReportError::Input {
                    field,
                    reason: format!("{len} values for {n} samples of path_length_mm"),
                });
            }
        }
        if !self.bounds.is_empty() && self.bounds.len() != self.waypoints.len() {
            return Err(ReportError::Input {
                field: "bounds",
                reason: format!(
                    "{} error bars for {} waypoints",
                    self.bounds.len(),
                    self.waypoints.len()
                ),
            });
        }
        for j in &self.joints {
            if j.values.len() != n {
                return Err(ReportError::Input {
                    field: "joints",
                    reason: format!(
                        "joint `{}` has {} values for {n} samples",
                        j.name,
                        j.values.len()
                    ),
                });
            }
        }
        Ok(())
    }
}

/// Which figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FigureKind {
    /// CAD, corrected and regenerated path in three projections and a 3-D view.
    Path,
    /// Position and rotation deviation along the path.
    Deviation,
    /// Joint values along the path with their limits.
    Joints,
    /// Manipulability along the path with `W0`.
    Manipulability,
    /// The error bar (95 % position and rotation bound) of every corrected waypoint along
    /// the path, extrapolated waypoints marked.
    Uncertainty,
}

impl FigureKind {
    /// All figures, in report order.
    pub const ALL: [FigureKind; 5] = [
        FigureKind::Path,
        FigureKind::Deviation,
        FigureKind::Joints,
        FigureKind::Manipulability,
        FigureKind::Uncertainty,
    ];

    /// File name without extension (`figure-path`, ...), for the caller that writes files.
    pub fn file_stem(self) -> &'static str {
        match self {
            FigureKind::Path => "figure-path",
            FigureKind::Deviation => "figure-deviation",
            FigureKind::Joints => "figure-joints",
            FigureKind::Manipulability => "figure-manipulability",
            FigureKind::Uncertainty => "figure-uncertainty",
        }
    }
}

/// One drawn figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Which figure.
    pub kind: FigureKind,
    /// Title drawn above the figure.
    pub title: String,
    /// Caption (frame, units, anything left out), also drawn at the bottom of the figure.
    pub caption: String,
    /// Width and height, px.
    pub size: (u32, u32),
    /// The SVG document.
    pub svg: String,
    /// The PNG file, when asked for.
    pub png: Option<Vec<u8>>,
}

/// Draws the figures of one [`FigureData`].
#[derive(Debug, Clone)]
pub struct Figures<'a> {
    data: &'a FigureData,
    png: bool,
    width: u32,
}

impl<'a> Figures<'a> {
    /// Figures of `data`, SVG and PNG, 1200 px wide.
    pub fn new(data: &'a FigureData) -> Figures<'a> {
        Figures {
            data,
            png: true,
            width: 1200,
        }
    }

    /// Whether to make PNG bytes too (default true).
    pub fn png(mut self, png: bool) -> Figures<'a> {
        self.png = png;
        self
    }

    /// Figure width in px (clamped to 600..=2400; default 1200).
    pub fn width(mut self, width: u32) -> Figures<'a> {
        self.width = width.clamp(600, 2400);
        self
    }

    /// Draws every figure ([`FigureKind::ALL`]); the joints figure is left out when there
    /// are no joints, the path figures when there are no samples.
    ///
    /// # Errors
    /// Series of mismatched length ([`ReportError::Input`]), or a drawing or encoding
    /// failure.
    pub fn render(&self) -> Result<Vec<Figure>> {
        self.data.check_lengths()?;
        let mut out = Vec::new();
        for kind in FigureKind::ALL {
            if kind == FigureKind::Joints && self.data.joints.is_empty() {
                continue;
            }
            if kind == FigureKind::Uncertainty && self.data.bounds.is_empty() {
                continue;
            }
            out.push(self.render_one(kind)?);
        }
        Ok(out)
    }

    /// Draws one figure.
    ///
    /// # Errors
    /// As [`Figures::render`].
    pub fn render_one(&self, kind: FigureKind) -> Result<Figure> {
        ensure_font()?;
        self.data.check_lengths()?;
        let layout = match kind {
            FigureKind::Path => path_layout(self.data, self.width),
            FigureKind::Deviation => deviation_layout(self.data, self.width),
            FigureKind::Joints => joints_layout(self.data, self.width),
            FigureKind::Manipulability => manipulability_layout(self.data, self.width),
            FigureKind::Uncertainty => uncertainty_layout(self.data, self.width),
        };
        let size = (self.width, layout.height);
        let stem = kind.file_stem();
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
            draw_layout(&root, &layout, false).map_err(|reason| ReportError::Draw {
                figure: stem,
                reason,
            })?;
            root.present().map_err(|e| ReportError::Draw {
                figure: stem,
                reason: e.to_string(),
            })?;
        }
        let png = if self.png {
            let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
                draw_layout(&root, &layout, true).map_err(|reason| ReportError::Draw {
                    figure: stem,
                    reason,
                })?;
                root.present().map_err(|e| ReportError::Draw {
                    figure: stem,
                    reason: e.to_string(),
                })?;
            }
            Some(encode_png(&rgb, size).map_err(|reason| ReportError::Png {
                figure: stem,
                reason,
            })?)
        } else {
            None
        };
        Ok(Figure {
            kind,
            title: layout.title.clone(),
            caption: layout.caption.clone(),
            size,
            svg,
            png,
        })
    }
}

fn encode_png(rgb: &[u8], (w, h): (u32, u32)) -> std::result::Result<Vec<u8>, String> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Default);
        let mut writer = enc.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(rgb).map_err(|e| e.to_string())?;
        writer.finish().map_err(|e| e.to_string())?;
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------
// Layout: everything decided (cleaned, decimated, ranged) before any backend draws.

const BLUE_C: RGBColor = RGBColor(31, 119, 180);
const RED_C: RGBColor = RGBColor(214, 39, 40);
const GREEN_C: RGBColor = RGBColor(44, 160, 44);
const GREY_C: RGBColor = RGBColor(90, 90, 90);
const ORANGE_C: RGBColor = RGBColor(255, 127, 14);
const PURPLE_C: RGBColor = RGBColor(148, 103, 189);
const SINGULAR_FILL: RGBAColor = RGBAColor(255, 165, 0, 0.22);
const INFEASIBLE_FILL: RGBAColor = RGBAColor(214, 39, 40, 0.18);
const LIMIT_FILL: RGBAColor = RGBAColor(214, 39, 40, 0.15);

struct Line {
    name: String,
    color: RGBColor,
    runs: Vec<Vec<(f64, f64)>>,
    dashed: bool,
    width: u32,
    markers: bool,
}

struct Band {
    x: (f64, f64),
    y: (f64, f64),
    fill: RGBAColor,
    legend: Option<String>,
}

struct HLine {
    y: f64,
    label: String,
    color: RGBColor,
}

struct Panel {
    title: String,
    x_label: String,
    y_label: String,
    x: (f64, f64),
    y: (f64, f64),
    lines: Vec<Line>,
    bands: Vec<Band>,
    hlines: Vec<HLine>,
    marks: Vec<(f64, Option<String>)>,
    legend: bool,
}

/// Runs of drawable 3-D points (a line is broken between runs).
type Runs3d = Vec<Vec<[f64; 3]>>;

/// One path series: name, colour, dashed, width, markers, runs.
type PathSeries<'a> = (&'a str, RGBColor, bool, u32, bool, &'a Runs3d);

struct View3d {
    title: String,
    range: [(f64, f64); 3],
    lines: Vec<(String, RGBColor, bool, Runs3d)>,
}

enum Cell {
    Plot(Box<Panel>),
    Plot3d(Box<View3d>),
    Empty(String),
}

struct Layout {
    title: String,
    caption: String,
    height: u32,
    rows: usize,
    cols: usize,
    cells: Vec<Cell>,
}

/// Below this magnitude a tick value is the axis's zero with rounding noise in it (a tick
/// computed as `start + k * step` gives 3.5e-18 instead of 0); no figure plots a quantity this
/// small.
const TICK_ZERO: f64 = 1e-12;

/// Tick labels: at most 4 decimals, trailing zeros trimmed, no "-0", rounding noise at zero
/// shown as 0.
fn tick(v: &f64) -> String {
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
fn short(v: f64) -> String {
    if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else if v.abs() >= 10.0 {
        format!("{v:.1}")
    } else {
        tick(&((v * 100.0).round() / 100.0))
    }
}

/// A range covering `values` (drawable only) and `extra`, padded by 5 %, never empty.
fn range_of(values: impl Iterator<Item = f64>, extra: &[f64]) -> (f64, f64) {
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

fn along(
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

fn x_range_of(data: &FigureData) -> (f64, f64) {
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

fn intervals(list: &[(f64, f64)], x: (f64, f64), dropped: &mut Dropped) -> Vec<(f64, f64)> {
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

fn waypoint_marks(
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

fn shading(data: &FigureData, x: (f64, f64), y: (f64, f64), dropped: &mut Dropped) -> Vec<Band> {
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

fn caption_with(base: &str, dropped: &Dropped, unit: &str) -> String {
    let extra = dropped.caption(unit);
    if extra.is_empty() {
        base.to_string()
    } else {
        format!("{base} {extra}")
    }
}

fn title_of(data: &FigureData, what: &str) -> String {
    if data.title.is_empty() {
        what.to_string()
    } else {
        format!("{}: {what}", data.title)
    }
}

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

fn path_layout(data: &FigureData, width: u32) -> Layout {
    let mut dropped = Dropped::default();
    let cad = clean::runs_3d(data.cad_mm.iter().copied(), &mut dropped);
    let corrected = clean::runs_3d(data.corrected_mm.iter().copied(), &mut dropped);
    let regenerated = clean::runs_3d(data.regenerated_mm.iter().copied(), &mut dropped);
    let all = || {
        cad.iter()
            .chain(&corrected)
            .chain(&regenerated)
            .flat_map(|r| r.iter().copied())
    };
    let range: [(f64, f64); 3] = [0, 1, 2].map(|a| range_of(all().map(|p| p[a]), &[]));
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
    let names = ["X", "Y", "Z"];
    let mut cells = Vec::new();
    for (a, b, label) in [
        (0usize, 1usize, "XY (top view)"),
        (0, 2, "XZ (front view)"),
        (1, 2, "YZ (side view)"),
    ] {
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
        cells.push(Cell::Plot(Box::new(Panel {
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
        })));
    }
    // a cube around the data so the 3-D view is not distorted
    let half = range.iter().map(|r| (r.1 - r.0) / 2.0).fold(0.0, f64::max);
    let cube = range.map(|r| ((r.0 + r.1) / 2.0 - half, (r.0 + r.1) / 2.0 + half));
    cells.push(Cell::Plot3d(Box::new(View3d {
        title: "3-D view (Z up)".into(),
        range: cube,
        lines: series
            .iter()
            .filter(|s| !s.5.is_empty())
            .map(|&(name, color, dashed, _, _, runs)| {
                (name.to_string(), color, dashed, runs.clone())
            })
            .collect(),
    })));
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

fn deviation_layout(data: &FigureData, width: u32) -> Layout {
    let mut dropped = Dropped::default();
    let x = x_range_of(data);
    let plot_w = width as f64 - 130.0;
    let mut cells = Vec::new();
    let parts = [
        (
            "position deviation",
            "position deviation (mm)",
            &data.position_deviation_mm,
            data.allowed_position_mm,
            BLUE_C,
            "mm",
        ),
        (
            "rotation deviation",
            "rotation deviation (deg)",
            &data.rotation_deviation_deg,
            data.allowed_rotation_deg,
            PURPLE_C,
            "deg",
        ),
    ];
    let mut notes = Vec::new();
    for (title, y_label, values, allowed, color, unit) in parts {
        let mut runs = along(
            &data.path_length_mm,
            values,
            x,
            plot_w as usize,
            &mut dropped,
        );
        let allowed_ok = clean::check(allowed, &mut dropped);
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
        let bands = shading(data, x, y, &mut dropped);
        let marks = waypoint_marks(data, x, plot_w, &mut dropped);
        cells.push(Cell::Plot(Box::new(Panel {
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
        })));
    }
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

/// One panel of the uncertainty figure: title, y label, the value drawn (display unit), colour.
type BoundPart = (
    &'static str,
    &'static str,
    fn(&crate::model::WaypointBound) -> f64,
    RGBColor,
);

fn uncertainty_layout(data: &FigureData, width: u32) -> Layout {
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

fn joints_layout(data: &FigureData, width: u32) -> Layout {
    let mut dropped = Dropped::default();
    let x = x_range_of(data);
    let cols = if data.joints.len() > 1 { 2 } else { 1 };
    let rows = data.joints.len().div_ceil(cols).max(1);
    let plot_w = width as f64 / cols as f64 - 120.0;
    let palette = [BLUE_C, ORANGE_C, GREEN_C, RED_C, PURPLE_C, GREY_C];
    let mut cells = Vec::new();
    for (i, j) in data.joints.iter().enumerate() {
        let runs = along(
            &data.path_length_mm,
            &j.values,
            x,
            plot_w as usize,
            &mut dropped,
        );
        let limits: Vec<f64> = [j.lower, j.upper]
            .into_iter()
            .filter(|v| drawable(*v))
            .collect();
        let y = range_of(runs.iter().flatten().map(|p| p.1), &limits);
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
        cells.push(Cell::Plot(Box::new(Panel {
            title: format!("{} ({limit_note})", j.name),
            x_label: "path length (mm)".into(),
            y_label: format!("{} ({})", j.name, j.unit.as_str()),
            x,
            y,
            lines: vec![Line {
                name: j.name.clone(),
                color: palette[i % palette.len()],
                runs,
                dashed: false,
                width: 2,
                markers: false,
            }],
            bands,
            hlines: vec![],
            marks: waypoint_marks(data, x, plot_w, &mut dropped),
            legend: false,
        })));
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

fn manipulability_layout(data: &FigureData, width: u32) -> Layout {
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

// ---------------------------------------------------------------------------------------
// Drawing (the same for every backend).

type DrawResult = std::result::Result<(), String>;

fn font(size: u32) -> TextStyle<'static> {
    (FAMILY, size).into_font().color(&BLACK)
}

/// `bitmap`: draw thick lines segment by segment (the bitmap rasteriser's joins of a
/// polyline spike far out of the plot at sharp reversals).
fn draw_layout<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    layout: &Layout,
    bitmap: bool,
) -> DrawResult {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (w, h) = root.dim_in_pixel();
    let (title, rest) = root.split_vertically(40);
    title
        .draw(&Text::new(
            layout.title.clone(),
            (w as i32 / 2, 22),
            font(22).pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(e)?;
    let (body, foot) = rest.split_vertically(h.saturating_sub(40 + 50));
    draw_caption(&foot, &layout.caption, w).map_err(e)?;
    let cells = body.split_evenly((layout.rows, layout.cols));
    for (area, cell) in cells.iter().zip(&layout.cells) {
        match cell {
            Cell::Plot(p) => draw_panel(area, p, bitmap)?,
            Cell::Plot3d(v) => draw_3d(area, v, bitmap)?,
            Cell::Empty(text) => {
                let (cw, ch) = area.dim_in_pixel();
                area.draw(&Text::new(
                    text.clone(),
                    (cw as i32 / 2, ch as i32 / 2),
                    font(16).pos(Pos::new(HPos::Center, VPos::Center)),
                ))
                .map_err(e)?;
            }
        }
    }
    Ok(())
}

/// The caption, wrapped to the figure width (two lines at most, by words).
fn draw_caption<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    width: u32,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let max_chars = (width as usize / 8).max(40);
    let mut lines: Vec<String> = vec![String::new()];
    for word in caption.split_whitespace() {
        let cur = lines.last_mut().map_or(0, |l| l.chars().count());
        if cur > 0 && cur + 1 + word.chars().count() > max_chars {
            lines.push(String::new());
        }
        if let Some(l) = lines.last_mut() {
            if !l.is_empty() {
                l.push(' ');
            }
            l.push_str(word);
        }
    }
    for (i, line) in lines.iter().take(3).enumerate() {
        area.draw(&Text::new(
            line.clone(),
            (14, 6 + 16 * i as i32),
            font(13).color(&RGBColor(60, 60, 60)),
        ))?;
    }
    Ok(())
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    bitmap: bool,
) -> DrawResult {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .margin_right(20)
        .caption(p.title.clone(), font(16))
        .x_label_area_size(42)
        .y_label_area_size(70)
        .build_cartesian_2d(p.x.0..p.x.1, p.y.0..p.y.1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(p.x_label.clone())
        .y_desc(p.y_label.clone())
        .x_labels(8)
        .y_labels(6)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(font(13))
        .axis_desc_style(font(14))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(e)?;
    for band in &p.bands {
        let anno = chart
            .draw_series(std::iter::once(Rectangle::new(
                [(band.x.0, band.y.0), (band.x.1, band.y.1)],
                band.fill.filled(),
            )))
            .map_err(e)?;
        if let Some(label) = &band.legend {
            let fill = band.fill;
            anno.label(label.clone())
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], fill.filled()));
        }
    }
    for h in &p.hlines {
        let color = h.color;
        chart
            .draw_series(DashedLineSeries::new(
                [(p.x.0, h.y), (p.x.1, h.y)],
                8,
                5,
                color.stroke_width(2),
            ))
            .map_err(e)?
            .label(h.label.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    for line in &p.lines {
        let style = line.color.stroke_width(line.width);
        let mut labelled = false;
        for run in &line.runs {
            let anno = if line.dashed {
                chart
                    .draw_series(DashedLineSeries::new(run.iter().copied(), 6, 4, style))
                    .map_err(e)?
            } else if bitmap && line.width > 1 {
                chart
                    .draw_series(
                        run.windows(2)
                            .map(|w| PathElement::new([w[0], w[1]], style)),
                    )
                    .map_err(e)?
            } else {
                chart
                    .draw_series(LineSeries::new(run.iter().copied(), style))
                    .map_err(e)?
            };
            if !labelled {
                let color = line.color;
                let width = line.width;
                anno.label(line.name.clone()).legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], color.stroke_width(width))
                });
                labelled = true;
            }
            if line.markers {
                chart
                    .draw_series(
                        run.iter()
                            .map(|&pt| Circle::new(pt, 4, line.color.filled())),
                    )
                    .map_err(e)?;
            }
        }
    }
    if !p.marks.is_empty() {
        let span = p.y.1 - p.y.0;
        // labelled waypoints get a longer tick; many waypoints get thin ones
        let thin = p.marks.len() > 40;
        chart
            .draw_series(p.marks.iter().map(|(x, label)| {
                let h = if label.is_some() { 0.05 } else { 0.025 };
                PathElement::new(
                    [(*x, p.y.0), (*x, p.y.0 + span * h)],
                    GREY_C.stroke_width(if thin { 1 } else { 2 }),
                )
            }))
            .map_err(e)?;
        chart
            .draw_series(p.marks.iter().filter_map(|(x, label)| {
                // keep the first and last labels inside the plot
                let near = (p.x.1 - p.x.0) * 0.02;
                let h = if *x - p.x.0 < near {
                    HPos::Left
                } else if p.x.1 - *x < near {
                    HPos::Right
                } else {
                    HPos::Center
                };
                label.as_ref().map(|l| {
                    Text::new(
                        l.clone(),
                        (*x, p.y.0 + span * 0.06),
                        font(11).color(&GREY_C).pos(Pos::new(h, VPos::Bottom)),
                    )
                })
            }))
            .map_err(e)?;
    }
    if p.legend {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font(font(13))
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

fn draw_3d<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    v: &View3d,
    bitmap: bool,
) -> DrawResult {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    // plotters' 3-D y axis points up: draw (X, Z, Y) so that the robot's Z is up.
    let [rx, ry, rz] = v.range;
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .caption(v.title.clone(), font(16))
        .build_cartesian_3d(rx.0..rx.1, rz.0..rz.1, ry.0..ry.1)
        .map_err(e)?;
    chart.with_projection(|mut pb| {
        pb.yaw = 0.6;
        pb.pitch = 0.35;
        pb.scale = 0.8;
        pb.into_matrix()
    });
    chart
        .configure_axes()
        .label_style(font(11))
        .x_formatter(&tick)
        .y_formatter(&tick)
        .z_formatter(&tick)
        .x_labels(4)
        .y_labels(4)
        .z_labels(4)
        .light_grid_style(RGBColor(235, 235, 235))
        .bold_grid_style(RGBColor(210, 210, 210))
        .axis_panel_style(RGBColor(250, 250, 250))
        .draw()
        .map_err(e)?;
    for (name, color, dashed, runs) in &v.lines {
        // thick polylines only in SVG (see `draw_layout`)
        let style = color.stroke_width(if *dashed || bitmap { 1 } else { 2 });
        let mut labelled = false;
        for run in runs {
            let anno = chart
                .draw_series(LineSeries::new(
                    run.iter().map(|p| (p[0], p[2], p[1])),
                    style,
                ))
                .map_err(e)?;
            if !labelled {
                let c = *color;
                anno.label(name.clone()).legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2))
                });
                labelled = true;
            }
        }
    }
    // axis names beyond the middle of the edges plotters puts the tick labels on
    let out = (rx.1 - rx.0) * 0.28;
    let names = [
        ("X (mm)", ((rx.0 + rx.1) / 2.0, rz.0, ry.1 + out)),
        ("Y (mm)", (rx.1 + out, rz.0, (ry.0 + ry.1) / 2.0)),
        ("Z (mm)", (rx.0, rz.1 + out * 0.2, ry.0)),
    ];
    chart
        .draw_series(
            names
                .iter()
                .map(|(t, at)| Text::new(t.to_string(), *at, font(13).color(&GREY_C))),
        )
        .map_err(e)?;
    Ok(())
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
