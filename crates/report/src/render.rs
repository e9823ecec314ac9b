//! Rendering the report model as `report.md` and a self-contained `report.html`.
//!
//! Both say the same in the same order: summary, the tool calibration (when the run
//! calibrated the tool), registration (how the work object moved,
//! residuals), the corrected frame in controller notation, the path verdict per segment or
//! program line, what the regeneration changed, what to do next, and the figures. The HTML
//! inlines the figures as SVG and carries its own style sheet: it loads nothing from
//! anywhere. The Markdown links the figures by their file names
//! ([`crate::FigureKind::file_stem`] + `.svg`), which the caller writes beside it.
//! Units are stated in every table header (mm, deg); the frame is the robot base frame.

use std::fmt::Write as _;

use crate::figures::Figure;
use crate::model::{PathSummary, RegistrationSummary, ReportInput, VerdictRow, WaypointChange};
use robocal_kinematics::pose::xyzrpy_from_pose;

fn mm(v_m: f64) -> String {
    fixed(v_m * 1e3, 3)
}

fn deg(v_rad: f64) -> String {
    fixed(v_rad.to_degrees(), 3)
}

fn fixed(v: f64, d: usize) -> String {
    if !v.is_finite() {
        return if v.is_nan() {
            "n/a".into()
        } else {
            "∞".into()
        };
    }
    let s = format!("{v:.d$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

fn w(v: f64) -> String {
    if v.is_finite() && v != 0.0 && v.abs() < 1e-3 {
        format!("{v:.2e}")
    } else {
        fixed(v, 4)
    }
}

/// A table: header and rows of plain text cells.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
    /// Row classes for the HTML (`bad`, `ok`, or empty).
    classes: Vec<&'static str>,
    /// Table class for the HTML (`verdicts` colours the verdict column), or empty.
    class: &'static str,
}

/// One block of the report.
enum Block {
    Heading(String),
    Para(String),
    List(Vec<String>),
    Table(Table),
    Verdict(bool, String),
}

fn verdict_word(ok: bool) -> &'static str {
    if ok { "FEASIBLE" } else { "NOT FEASIBLE" }
}

fn tool_text(t: &nalgebra::Isometry3<f64>) -> String {
    let v = xyzrpy_from_pose(t);
    format!(
        "x {} y {} z {} mm, u {} v {} w {} deg",
        mm(v[0]),
        mm(v[1]),
        mm(v[2]),
        deg(v[3]),
        deg(v[4]),
        deg(v[5])
    )
}

/// The section "Tool (TCP) calibration": the calibrated tool with its bounds, the stated
/// one beside it, which was used, the residual of every pose and the warnings.
fn tool_blocks(b: &mut Vec<Block>, tool: &crate::model::ToolSummary) {
    b.push(Block::Heading("Tool (TCP) calibration".into()));
    let p = tool.point_base;
    b.push(Block::Para(format!(
        "The tool (flange to TCP, in the flange frame; R = Rz(w) Ry(v) Rx(u)) was calibrated \
         from the {} poses of {} ({} method): {}. 95 % bound: position +- {} mm, {}. The fixed \
         point the tip touched lies at ({}, {}, {}) mm in the robot base frame; residual RMS \
         {} mm.",
        tool.rows.len(),
        tool.poses,
        tool.method,
        tool_text(&tool.calibrated),
        mm(tool.uncertainty_95_m),
        tool.uncertainty_95_rad
            .map_or("orientation given, not measured".to_string(), |r| {
                format!("orientation +- {} deg", deg(r))
            }),
        mm(p.x),
        mm(p.y),
        mm(p.z),
        mm(tool.rms_m)
    )));
    let mut used = String::new();
    if let Some(s) = &tool.stated {
        let _ = write!(used, "The cell also states the tool {}. ", tool_text(s));
    }
    let _ = write!(
        used,
        "This run used the {} tool: {}.",
        tool.used_name,
        tool_text(&tool.used)
    );
    b.push(Block::Para(used));
    b.push(Block::Table(Table {
        class: "",
        header: vec![
            "pose".into(),
            "role".into(),
            "residual (mm)".into(),
            "left out of the fit (mm)".into(),
            "outlier".into(),
        ],
        classes: tool
            .rows
            .iter()
            .map(|r| if r.outlier { "bad" } else { "" })
            .collect(),
        rows: tool
            .rows
            .iter()
            .map(|r| {
                vec![
                    r.label.clone(),
                    r.role.clone(),
                    r.residual_m.map_or("-".into(), mm),
                    r.leave_one_out_m.map_or("-".into(), mm),
                    if r.outlier { "yes".into() } else { "no".into() },
                ]
            })
            .collect(),
    }));
    if !tool.warnings.is_empty() {
        b.push(Block::List(
            tool.warnings
                .iter()
                .map(|w| format!("Warning: {w}"))
                .collect(),
        ));
    }
}

/// The report as blocks, section by section in report order.
fn blocks(input: &ReportInput) -> Vec<Block> {
    let mut b = Vec::new();
    summary_blocks(&mut b, input);
    if let Some(tool) = &input.tool {
        tool_blocks(&mut b, tool);
    }
    if let Some(reg) = &input.registration {
        registration_blocks(&mut b, reg);
        frame_blocks(&mut b, reg);
    }
    if let Some(path) = &input.path {
        verdict_blocks(&mut b, path);
        stretch_blocks(&mut b, path);
        singular_blocks(&mut b, path);
        change_blocks(&mut b, path);
    }
    b.push(Block::Heading("What to do next".into()));
    b.push(Block::List(input.next_steps()));
    if !input.notes.is_empty() {
        b.push(Block::Heading("Notes".into()));
        for n in &input.notes {
            b.push(Block::Para(n.clone()));
        }
    }
    b
}

/// The top of the report: the path's verdict (when there is a path) and the summary
/// paragraph (robot, command, frame and units, the path's length and largest deviation).
fn summary_blocks(b: &mut Vec<Block>, input: &ReportInput) {
    let mut summary = format!(
        "Robot: {}. Command: {}. All positions are in the robot base frame, lengths in mm and \
         angles in degrees unless a column says otherwise.",
        if input.robot.is_empty() {
            "unnamed"
        } else {
            &input.robot
        },
        if input.command.is_empty() {
            "-"
        } else {
            &input.command
        }
    );
    if let Some(path) = &input.path {
        let _ = write!(
            summary,
            " The path ({} mm, {} samples) is {}: largest deviation {} mm and {} deg (allowed {} \
             mm and {} deg).",
            mm(path.path_length_m),
            path.samples,
            if path.feasible {
                "feasible"
            } else if path.within_max_deviation {
                "not feasible as programmed, but regenerated within the allowed deviation"
            } else {
                "not feasible"
            },
            mm(path.max_position_deviation_m),
            deg(path.max_rotation_deviation_rad),
            mm(path.allowed_position_m),
            deg(path.allowed_rotation_rad)
        );
        b.push(verdict_block(path));
    }
    b.push(Block::Para(summary));
}

/// The verdict line of a path: feasible, regenerated within the allowed deviation (usable),
/// or not feasible.
fn verdict_block(path: &PathSummary) -> Block {
    let usable = path.feasible || path.within_max_deviation;
    Block::Verdict(
        usable,
        if path.feasible {
            format!(
                "{}: every segment can be followed within the allowed deviation.",
                verdict_word(true)
            )
        } else if path.within_max_deviation {
            format!(
                "{} as programmed, REGENERATED within the allowed deviation: the outputs \
                 are usable; see the segments marked below.",
                verdict_word(false)
            )
        } else {
            format!(
                "{}: see the segments marked below and what to do next.",
                verdict_word(false)
            )
        },
    )
}

/// The section "How the work object moved": the movement of the work-object origin and its
/// rotation, the correction `C`, the residuals and the table of point pairs.
fn registration_blocks(b: &mut Vec<Block>, reg: &RegistrationSummary) {
    b.push(Block::Heading("How the work object moved".into()));
    // The CAD frame is inverse(C) * corrected; its origin moved to the corrected one's.
    let cad_frame = reg.correction.inverse() * reg.corrected_frame;
    let t = reg.corrected_frame.translation.vector - cad_frame.translation.vector;
    let c = reg.correction.translation.vector;
    let (angle, axis) = reg.rotation_axis_angle();
    let rpy = xyzrpy_from_pose(&reg.correction);
    b.push(Block::Para(format!(
        "Registration: {}, from {} point pairs. The measured work-object origin lies \
         dX {} mm, dY {} mm, dZ {} mm ({} mm in all) from its CAD position, and the work \
         object is rotated by {} deg about the axis ({}, {}, {}); as roll/pitch/yaw about \
         the base X/Y/Z axes: {} / {} / {} deg. As the base-frame correction \
         C (p_real = C p_cad) this is that rotation with the translation ({}, {}, {}) mm, \
         which is where C takes the base origin.",
        reg.method,
        reg.pairs.len(),
        mm(t.x),
        mm(t.y),
        mm(t.z),
        mm(t.norm()),
        deg(angle),
        fixed(axis.x, 3),
        fixed(axis.y, 3),
        fixed(axis.z, 3),
        deg(rpy[3]),
        deg(rpy[4]),
        deg(rpy[5]),
        mm(c.x),
        mm(c.y),
        mm(c.z)
    )));
    let outliers = reg.pairs.iter().filter(|p| p.outlier).count();
    b.push(Block::Para(format!(
        "Residual RMS {} mm (acceptable: {} mm), largest residual {} mm, {} outlier{}.",
        mm(reg.rms_m),
        mm(reg.acceptable_rms_m),
        mm(reg.max_residual_m()),
        outliers,
        if outliers == 1 { "" } else { "s" }
    )));
    b.push(Block::Table(pair_table(reg)));
}

/// The point pairs: residual, residual when left out of the fit, outlier (outliers marked).
fn pair_table(reg: &RegistrationSummary) -> Table {
    Table {
        class: "",
        header: vec![
            "pair".into(),
            "residual (mm)".into(),
            "left out of the fit (mm)".into(),
            "outlier".into(),
        ],
        classes: reg
            .pairs
            .iter()
            .map(|p| if p.outlier { "bad" } else { "" })
            .collect(),
        rows: reg
            .pairs
            .iter()
            .map(|p| {
                vec![
                    p.label.clone(),
                    mm(p.residual_m),
                    p.leave_one_out_m.map_or("-".into(), mm),
                    if p.outlier { "yes".into() } else { "no".into() },
                ]
            })
            .collect(),
    }
}

/// The section "The corrected frame ... for the controller": the corrected work-object frame
/// in each controller's notation.
fn frame_blocks(b: &mut Vec<Block>, reg: &RegistrationSummary) {
    b.push(Block::Heading(format!(
        "The corrected frame `{}` for the controller",
        reg.frame_name
    )));
    b.push(Block::Para(
        "The corrected work-object frame in the robot base frame, in each controller's \
         notation:"
            .into(),
    ));
    b.push(Block::Table(Table {
        class: "",
        header: vec!["controller".into(), "units".into(), "frame".into()],
        classes: vec![""; reg.notations.len()],
        rows: reg
            .notations
            .iter()
            .map(|c| vec![c.controller.into(), c.units.into(), format!("`{}`", c.text)])
            .collect(),
    }));
}

/// The section "Verdict per segment": how the path was checked, the smallest `W`, and one
/// row per segment (or program line).
fn verdict_blocks(b: &mut Vec<Block>, path: &PathSummary) {
    b.push(Block::Heading("Verdict per segment".into()));
    b.push(Block::Para(format!(
        "Checked with the `{}` IK rule, sample by sample. Where: distance along the desired \
         path from its start. Smallest manipulability W {} (damping starts below W0 = {}, \
         {}).",
        path.rule,
        w(path.min_manipulability),
        w(path.w0),
        path.w0_basis
    )));
    b.push(Block::Table(Table {
        class: "verdicts",
        header: vec![
            "segment".into(),
            "from (mm)".into(),
            "to (mm)".into(),
            "verdict".into(),
            "reasons".into(),
            "first problem at (mm)".into(),
            "max position dev. (mm)".into(),
            "max rotation dev. (deg)".into(),
            "min W".into(),
        ],
        classes: path
            .rows
            .iter()
            .map(|r| if r.feasible { "ok" } else { "bad" })
            .collect(),
        rows: path.rows.iter().map(verdict_row).collect(),
    }));
}

/// The cells of one segment's row of the verdict table.
fn verdict_row(r: &VerdictRow) -> Vec<String> {
    vec![
        r.label.clone(),
        fixed(r.start_m * 1e3, 1),
        fixed(r.end_m * 1e3, 1),
        if r.feasible {
            "ok".into()
        } else {
            "not feasible".into()
        },
        if r.reasons.is_empty() {
            "-".into()
        } else {
            r.reasons.join(", ")
        },
        r.first_problem_m.map_or("-".into(), |v| fixed(v * 1e3, 1)),
        mm(r.max_position_deviation_m),
        deg(r.max_rotation_deviation_rad),
        w(r.min_manipulability),
    ]
}

/// The problems over a stretch of the path (`wrist-flip`, `joint-speed`), when there are
/// any: reason, the segments it spans, what happens.
fn stretch_blocks(b: &mut Vec<Block>, path: &PathSummary) {
    if path.stretches.is_empty() {
        return;
    }
    let label = |to: usize| {
        path.rows
            .iter()
            .find(|r| r.to == to)
            .map_or_else(|| format!("P{to}"), |r| r.label.clone())
    };
    b.push(Block::Para(
        "Problems over a stretch of the path (not at one sample):".into(),
    ));
    b.push(Block::Table(Table {
        class: "",
        header: vec!["reason".into(), "segments".into(), "what happens".into()],
        classes: vec!["bad"; path.stretches.len()],
        rows: path
            .stretches
            .iter()
            .map(|p| {
                let where_ = if p.segments[0] == p.segments[1] {
                    label(p.segments[0])
                } else {
                    format!("{} .. {}", label(p.segments[0]), label(p.segments[1]))
                };
                vec![p.reason.clone(), where_, p.detail.clone()]
            })
            .collect(),
    }));
}

/// The stretches near a singularity (`W < W0`), when there are any.
fn singular_blocks(b: &mut Vec<Block>, path: &PathSummary) {
    if path.singular.is_empty() {
        return;
    }
    b.push(Block::Para(format!(
        "Near a singularity (W < W0) on {} stretch{}:",
        path.singular.len(),
        if path.singular.len() == 1 { "" } else { "es" }
    )));
    b.push(Block::Table(Table {
        class: "",
        header: vec![
            "from (mm)".into(),
            "to (mm)".into(),
            "min W".into(),
            "max position dev. (mm)".into(),
        ],
        classes: vec![""; path.singular.len()],
        rows: path
            .singular
            .iter()
            .map(|s| {
                vec![
                    fixed(s.start_m * 1e3, 1),
                    fixed(s.end_m * 1e3, 1),
                    w(s.min_manipulability),
                    mm(s.max_position_deviation_m),
                ]
            })
            .collect(),
    }));
}

/// The section "What the correction and the regeneration changed": the largest changes, the
/// error bars (when every waypoint has one) and the table of waypoints.
fn change_blocks(b: &mut Vec<Block>, path: &PathSummary) {
    b.push(Block::Heading(
        "What the correction and the regeneration changed".into(),
    ));
    let max_corr = path
        .changes
        .iter()
        .filter_map(|c| c.correction_m)
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))));
    let max_regen = path
        .changes
        .iter()
        .map(|c| c.regeneration_m)
        .fold(0.0, f64::max);
    let max_regen_rot = path
        .changes
        .iter()
        .map(|c| c.regeneration_rad)
        .fold(0.0, f64::max);
    b.push(Block::Para(format!(
        "{}The regenerated waypoints lie at most {} mm and {} deg from the corrected ones.",
        max_corr
            .map(|m| format!("The correction moved the waypoints by up to {} mm. ", mm(m)))
            .unwrap_or_default(),
        mm(max_regen),
        deg(max_regen_rot)
    )));
    let columns = ChangeColumns {
        cad: max_corr.is_some(),
        bounds: !path.changes.is_empty() && path.changes.iter().all(|c| c.bound.is_some()),
    };
    if columns.bounds
        && let Some(para) = error_bar_para(path)
    {
        b.push(para);
    }
    b.push(Block::Table(change_table(path, columns)));
}

/// The paragraph on the error bars: what they bound, the largest, and how many waypoints
/// are extrapolated; `None` without bounds.
fn error_bar_para(path: &PathSummary) -> Option<Block> {
    let worst = path
        .changes
        .iter()
        .filter_map(|c| c.bound.map(|b| (c, b)))
        .max_by(|a, b| a.1.position_95_m.total_cmp(&b.1.position_95_m));
    let extrapolated = path
        .changes
        .iter()
        .filter(|c| c.bound.is_some_and(|b| b.extrapolated))
        .count();
    let (c, bound) = worst?;
    Some(Block::Para(format!(
        "Error bars: each corrected waypoint lies within the bound below of where it belongs on the real work object, with 95 % probability, as far as the measurement noise of the point pairs goes (not the robot's own accuracy). The largest is {} mm / {} deg at {}.{}",
        mm(bound.position_95_m),
        deg(bound.rotation_95_rad),
        c.label,
        if extrapolated > 0 {
            format!(
                " {extrapolated} waypoint(s) lie outside the region of the measured points (marked \"yes\"): their correction is extrapolated, and the bound grows with the distance."
            )
        } else {
            String::new()
        }
    )))
}

/// Which optional columns the table of waypoint changes has.
#[derive(Debug, Clone, Copy)]
struct ChangeColumns {
    /// CAD -> corrected (the CAD path is known).
    cad: bool,
    /// The 95 % bounds and whether the waypoint is extrapolated (every waypoint has one).
    bounds: bool,
}

/// The table of waypoint changes; a row whose regeneration moved it beyond the allowed
/// deviation is marked.
fn change_table(path: &PathSummary, columns: ChangeColumns) -> Table {
    let mut header = vec!["waypoint".to_string()];
    if columns.cad {
        header.push("CAD -> corrected (mm)".into());
    }
    header.push("corrected -> regenerated (mm)".into());
    header.push("corrected -> regenerated (deg)".into());
    if columns.bounds {
        header.push("95 % bound (mm)".into());
        header.push("95 % bound (deg)".into());
        header.push("extrapolated".into());
    }
    Table {
        class: "",
        header,
        classes: path
            .changes
            .iter()
            .map(|c| {
                if c.regeneration_m > path.allowed_position_m
                    || c.regeneration_rad > path.allowed_rotation_rad
                {
                    "bad"
                } else {
                    ""
                }
            })
            .collect(),
        rows: path
            .changes
            .iter()
            .map(|c| change_row(c, columns))
            .collect(),
    }
}

/// The cells of one waypoint's row of the change table.
fn change_row(c: &WaypointChange, columns: ChangeColumns) -> Vec<String> {
    let mut row = vec![c.label.clone()];
    if columns.cad {
        row.push(c.correction_m.map_or("-".into(), mm));
    }
    row.push(mm(c.regeneration_m));
    row.push(deg(c.regeneration_rad));
    if columns.bounds
        && let Some(bound) = c.bound
    {
        row.push(mm(bound.position_95_m));
        row.push(deg(bound.rotation_95_rad));
        row.push(if bound.extrapolated { "yes" } else { "no" }.into());
    }
    row
}

fn title_of(input: &ReportInput) -> String {
    if input.title.is_empty() {
        "robocal report".into()
    } else {
        format!("robocal report: {}", input.title)
    }
}

/// Text for Markdown with no raw HTML: outside `` `code` `` spans `&`, `<` and backslashes are
/// backslash-escaped (a file or model name may hold markup; `>` opens no tag); code spans,
/// where Markdown shows every character literally, are kept. With an odd number of backticks
/// there are no code spans: the backticks are escaped and everything else is too.
fn md_text(s: &str) -> String {
    let escape = |part: &str, out: &mut String| {
        for c in part.chars() {
            match c {
                '&' | '<' | '\\' => {
                    out.push('\\');
                    out.push(c);
                }
                _ => out.push(c),
            }
        }
    };
    let mut out = String::with_capacity(s.len());
    if s.matches('`').count() % 2 == 1 {
        for (i, part) in s.split('`').enumerate() {
            if i > 0 {
                out.push_str("\\`");
            }
            escape(part, &mut out);
        }
        return out;
    }
    for (i, part) in s.split('`').enumerate() {
        if i % 2 == 1 {
            out.push('`');
            out.push_str(part);
            out.push('`');
        } else {
            escape(part, &mut out);
        }
    }
    out
}

fn md_cell(s: &str) -> String {
    md_text(s).replace('|', "\\|").replace('\n', " ")
}

/// `report.md`: the report as Markdown, the figures linked as `<file_stem>.svg`.
pub fn render_markdown(input: &ReportInput, figures: &[Figure]) -> String {
    let mut out = format!("# {}\n\n", md_cell(&title_of(input)));
    for block in blocks(input) {
        match block {
            Block::Heading(h) => {
                let _ = write!(out, "## {}\n\n", md_cell(&h));
            }
            Block::Para(p) => {
                let _ = write!(out, "{}\n\n", md_text(&p));
            }
            Block::Verdict(_, text) => {
                let _ = write!(out, "**{}**\n\n", md_cell(&text));
            }
            Block::List(items) => {
                for (i, item) in items.iter().enumerate() {
                    let _ = writeln!(out, "{}. {}", i + 1, md_cell(item));
                }
                out.push('\n');
            }
            Block::Table(t) => {
                let _ = writeln!(
                    out,
                    "| {} |",
                    t.header
                        .iter()
                        .map(|h| md_cell(h))
                        .collect::<Vec<_>>()
                        .join(" | ")
                );
                let _ = writeln!(out, "|{}", "---|".repeat(t.header.len()));
                for row in &t.rows {
                    let _ = writeln!(
                        out,
                        "| {} |",
                        row.iter()
                            .map(|c| md_cell(c))
                            .collect::<Vec<_>>()
                            .join(" | ")
                    );
                }
                out.push('\n');
            }
        }
    }
    if !figures.is_empty() {
        out.push_str("## Figures\n\n");
        for f in figures {
            let _ = write!(
                out,
                "![{}]({}.svg)\n\n*{}*\n\n",
                md_cell(&f.title),
                f.kind.file_stem(),
                md_cell(&f.caption)
            );
        }
    }
    out
}

fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            _ => o.push(c),
        }
    }
    o
}

/// Escapes `s` and turns `` `code` `` spans into `<code>`.
fn inline(s: &str) -> String {
    let mut out = String::new();
    for (i, part) in s.split('`').enumerate() {
        if i % 2 == 1 {
            let _ = write!(out, "<code>{}</code>", esc(part));
        } else {
            out.push_str(&esc(part));
        }
    }
    out
}

const CSS: &str = "\
body{font-family:-apple-system,'Segoe UI',Roboto,'DejaVu Sans',Arial,sans-serif;color:#1d1d1f;\
max-width:1240px;margin:0 auto;padding:24px 28px 60px;line-height:1.5;background:#fff}\
h1{font-size:1.7em;margin:0 0 .6em;border-bottom:2px solid #1f77b4;padding-bottom:.2em}\
h2{font-size:1.25em;margin:1.8em 0 .6em;color:#12446b}\
p{margin:.5em 0}\
code{font-family:'DejaVu Sans Mono',Menlo,Consolas,monospace;font-size:.92em;background:#f3f5f7;\
padding:1px 4px;border-radius:3px}\
table{border-collapse:collapse;margin:.6em 0 1em;font-size:.92em}\
th,td{border:1px solid #d0d7de;padding:4px 9px;text-align:left;vertical-align:top}\
th{background:#eef2f6;font-weight:600}\
td{font-variant-numeric:tabular-nums}\
tr.bad td{background:#fdecec}\
table.verdicts tr.ok td:nth-child(4){color:#1a7f37;font-weight:600}\
table.verdicts tr.bad td:nth-child(4){color:#b42318;font-weight:600}\
.verdict{font-size:1.15em;font-weight:700;padding:10px 14px;border-radius:6px;margin:.4em 0 1em}\
.verdict.ok{background:#e6f4ea;color:#1a7f37;border:1px solid #a6d8b5}\
.verdict.bad{background:#fdecec;color:#b42318;border:1px solid #f3b1ad}\
ol li{margin:.25em 0}\
figure{margin:1.2em 0 2em}\
figure svg{width:100%;height:auto;border:1px solid #e1e4e8}\
figcaption{color:#555;font-size:.9em;margin-top:.3em}\
pre{background:#f3f5f7;padding:8px 12px;border-radius:4px}\
";

/// `report.html`: one self-contained page (inline style sheet, figures inlined as SVG, no
/// scripts, nothing loaded from elsewhere).
pub fn render_html(input: &ReportInput, figures: &[Figure]) -> String {
    let title = title_of(input);
    let mut out = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n<style>{CSS}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
        esc(&title),
        esc(&title)
    );
    for block in blocks(input) {
        match block {
            Block::Heading(h) => {
                let _ = writeln!(out, "<h2>{}</h2>", inline(&h));
            }
            Block::Para(p) => {
                let _ = writeln!(out, "<p>{}</p>", inline(&p));
            }
            Block::Verdict(ok, text) => {
                let _ = writeln!(
                    out,
                    "<div class=\"verdict {}\">{}</div>",
                    if ok { "ok" } else { "bad" },
                    esc(&text)
                );
            }
            Block::List(items) => {
                out.push_str("<ol>\n");
                for item in items {
                    let _ = writeln!(out, "<li>{}</li>", inline(&item));
                }
                out.push_str("</ol>\n");
            }
            Block::Table(t) => {
                if t.class.is_empty() {
                    out.push_str("<table>\n<thead><tr>");
                } else {
                    let _ = write!(out, "<table class=\"{}\">\n<thead><tr>", t.class);
                }
                for h in &t.header {
                    let _ = write!(out, "<th>{}</th>", esc(h));
                }
                out.push_str("</tr></thead>\n<tbody>\n");
                for (i, row) in t.rows.iter().enumerate() {
                    let class = t.classes.get(i).copied().unwrap_or("");
                    if class.is_empty() {
                        out.push_str("<tr>");
                    } else {
                        let _ = write!(out, "<tr class=\"{class}\">");
                    }
                    for c in row {
                        let _ = write!(out, "<td>{}</td>", inline(c));
                    }
                    out.push_str("</tr>\n");
                }
                out.push_str("</tbody>\n</table>\n");
            }
        }
    }
    if !figures.is_empty() {
        out.push_str("<h2>Figures</h2>\n");
        // each figure carries its caption (frame, units, values left out) inside the SVG
        for f in figures {
            let svg = f.svg.trim_start();
            // only an <svg> element is inlined (never a document prologue)
            let svg = svg.find("<svg").map_or("", |i| &svg[i..]);
            let _ = writeln!(
                out,
                "<figure id=\"{}\">\n{}\n</figure>",
                f.kind.file_stem(),
                svg
            );
        }
    }
    out.push_str("</body>\n</html>\n");
    out
}
