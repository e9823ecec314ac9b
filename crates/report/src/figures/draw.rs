//! Drawing a laid-out figure, the same for every backend (SVG text, the PNG's bitmap).

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::FAMILY;
use super::layout::{Band, Cell, GREY_C, Layout, Line, Panel, View3d, tick};

type DrawResult = std::result::Result<(), String>;

fn font(size: u32) -> TextStyle<'static> {
    (FAMILY, size).into_font().color(&BLACK)
}

/// `bitmap`: draw thick lines segment by segment (the bitmap rasteriser's joins of a
/// polyline spike far out of the plot at sharp reversals).
pub(super) fn draw_layout<DB: DrawingBackend>(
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

/// The 2-D chart of a panel: path length or a coordinate across, the value up (mm, deg, W).
type Chart2d<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// One panel: its mesh, then bands, horizontal lines, series, waypoint marks and the legend,
/// in that order (later ones on top).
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
    draw_bands(&mut chart, &p.bands)?;
    draw_hlines(&mut chart, p)?;
    for line in &p.lines {
        draw_line(&mut chart, line, bitmap)?;
    }
    if !p.marks.is_empty() {
        draw_marks(&mut chart, p)?;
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

/// The shaded bands of a panel, each with its legend entry when it has one.
fn draw_bands<DB: DrawingBackend>(chart: &mut Chart2d<'_, DB>, bands: &[Band]) -> DrawResult {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    for band in bands {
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
    Ok(())
}

/// The dashed horizontal lines of a panel across its whole x range, with legend entries.
fn draw_hlines<DB: DrawingBackend>(chart: &mut Chart2d<'_, DB>, p: &Panel) -> DrawResult {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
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
    Ok(())
}

/// One series of a panel, run by run: dashed, segment by segment (thick lines on a bitmap,
/// see [`draw_layout`]) or as one polyline; the first run carries the legend entry, and
/// every point gets a dot when the series has markers.
fn draw_line<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    line: &Line,
    bitmap: bool,
) -> DrawResult {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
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
    Ok(())
}

/// The waypoint ticks at the bottom of a panel (labelled ones longer, thin ones when there
/// are many) and their labels, the first and last kept inside the plot.
fn draw_marks<DB: DrawingBackend>(chart: &mut Chart2d<'_, DB>, p: &Panel) -> DrawResult {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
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
    Ok(())
}

/// One 3-D view: plotters draws (X, Z, Y) with its y axis up, so the robot's Z is up.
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
