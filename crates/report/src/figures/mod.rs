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
//!
//! The parts: `data` fills [`FigureData`] from a regeneration, `layout` holds what every
//! figure is laid out of (panels, lines, bands, ranges, tick labels), one module per figure
//! kind (`path`, `deviation`, `joints`, `manipulability`, `uncertainty`) lays its figure out,
//! and `draw` draws a layout on any `plotters` backend.

mod data;
mod deviation;
mod draw;
mod joints;
mod layout;
mod manipulability;
mod path;
mod uncertainty;

use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::error::{ReportError, Result};

use self::deviation::deviation_layout;
use self::draw::draw_layout;
use self::joints::joints_layout;
use self::manipulability::manipulability_layout;
use self::path::path_layout;
use self::uncertainty::uncertainty_layout;

/// DejaVu Sans (Bitstream Vera licence, see `assets/DejaVuSans-LICENSE.txt`).
static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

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
