//! Robot paths: waypoints with a move type, tags and a speed, and their CSV form.
//!
//! # CSV format
//!
//! One waypoint per line, columns `x,y,z,u,v,w[,move][,tag][,speed]`:
//!
//! - `x, y, z`: position, `u, v, w`: roll-pitch-yaw with `R = Rz(w) Ry(v) Rx(u)` (the
//!   thesis's convention). Millimetres and degrees unless [`CsvOptions::units`] says otherwise.
//! - `move`: `J` (joint move) or `L` (linear move), case-insensitive; `joint` and `linear`
//!   are accepted too. Empty means `L`. The move type of waypoint `j` is the motion *into*
//!   `j` from `j - 1` (as in a robot program's `MoveL target`); the first waypoint's move
//!   type is not used.
//! - `tag`: empty, or one or more of `approach`, `process`, `via` separated by `|`. Like the
//!   move type, a tag on waypoint `j` describes the segment `j - 1 -> j`: the thesis's
//!   approach segment 6 -> 7 is written as an `approach` tag on waypoint 7.
//! - `speed`: optional, in length unit per second (mm/s by default).
//!
//! An optional header names the columns (in any order); a name may carry its unit as a
//! suffix (`x_mm`, `u_deg`, `speed_mm_s`), which then overrides the default unit. Columns
//! named `row`, `index` or `point` are ignored (the thesis tables number their rows). Blank
//! lines and lines starting with `#` are skipped.

use nalgebra::Isometry3;
use robocal_kinematics::pose::{AngleUnit, LengthUnit, Units, pose_from_xyzrpy, xyzrpy_from_pose};

use crate::error::{PathError, Result};

/// How the robot moves into a waypoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum MoveType {
    /// Joint move: interpolated in joint space between the end configurations.
    #[serde(rename = "J")]
    Joint,
    /// Linear move: the TCP follows the straight line (and the slerp of the orientations).
    #[serde(rename = "L")]
    Linear,
}

impl MoveType {
    /// `"J"` or `"L"`.
    pub fn as_str(self) -> &'static str {
        match self {
            MoveType::Joint => "J",
            MoveType::Linear => "L",
        }
    }
}

/// What a segment is for. Only [`Tag::Approach`] changes the check (its length and direction
/// must be preserved); the others are carried through to the outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Tag {
    /// An approach (or retract) segment: length and direction must be kept.
    Approach,
    /// A process segment (welding, gluing, ...).
    Process,
    /// A via point, only there to shape the motion.
    Via,
}

impl Tag {
    /// The tag as written in a CSV file.
    pub fn as_str(self) -> &'static str {
        match self {
            Tag::Approach => "approach",
            Tag::Process => "process",
            Tag::Via => "via",
        }
    }

    fn parse(text: &str) -> Option<Tag> {
        match text.trim().to_ascii_lowercase().as_str() {
            "approach" => Some(Tag::Approach),
            "process" => Some(Tag::Process),
            "via" => Some(Tag::Via),
            _ => None,
        }
    }
}

/// One waypoint: a pose (SI) and how to get there.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoint {
    /// The TCP pose in the path's frame (work object or robot base), SI.
    pub pose: Isometry3<f64>,
    /// The motion into this waypoint.
    pub move_type: MoveType,
    /// Tags of the segment into this waypoint.
    pub tags: Vec<Tag>,
    /// Programmed speed, m/s, when given.
    pub speed_m_s: Option<f64>,
}

impl Waypoint {
    /// A linear-move waypoint without tags or speed.
    pub fn linear(pose: Isometry3<f64>) -> Waypoint {
        Waypoint {
            pose,
            move_type: MoveType::Linear,
            tags: Vec::new(),
            speed_m_s: None,
        }
    }

    /// A joint-move waypoint without tags or speed.
    pub fn joint(pose: Isometry3<f64>) -> Waypoint {
        Waypoint {
            move_type: MoveType::Joint,
            ..Waypoint::linear(pose)
        }
    }

    /// The same waypoint with an extra tag.
    pub fn with_tag(mut self, tag: Tag) -> Waypoint {
        if !self.tags.contains(&tag) {
            self.tags.push(tag);
        }
        self
    }

    /// True when the segment into this waypoint carries `tag`.
    pub fn has_tag(&self, tag: Tag) -> bool {
        self.tags.contains(&tag)
    }
}

/// A robot path: waypoints in order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Path {
    /// The waypoints.
    pub waypoints: Vec<Waypoint>,
}

impl Path {
    /// A path of the given waypoints.
    pub fn new(waypoints: Vec<Waypoint>) -> Path {
        Path { waypoints }
    }

    /// Number of waypoints.
    pub fn len(&self) -> usize {
        self.waypoints.len()
    }

    /// True when there are no waypoints.
    pub fn is_empty(&self) -> bool {
        self.waypoints.is_empty()
    }

    /// The path expressed in another frame: every pose becomes `new_from_old * pose`.
    ///
    /// With `new_from_old = base_from_object` this turns a work-object path into a robot
    /// base path; with the thesis's `R_T_V` it is eq 3.8, `RPM = R_T_V * VPM`.
    pub fn transformed(&self, new_from_old: &Isometry3<f64>) -> Path {
        Path {
            waypoints: self
                .waypoints
                .iter()
                .map(|w| Waypoint {
                    pose: new_from_old * w.pose,
                    ..w.clone()
                })
                .collect(),
        }
    }

    /// `(from, to)` of every segment tagged `approach` (`to = from + 1`).
    pub fn approach_segments(&self) -> Vec<(usize, usize)> {
        (1..self.waypoints.len())
            .filter(|&j| self.waypoints[j].has_tag(Tag::Approach))
            .map(|j| (j - 1, j))
            .collect()
    }
}

/// How to read a path CSV.
#[derive(Debug, Clone)]
pub struct CsvOptions {
    /// Units of positions and angles when the header does not state them (default mm, deg).
    pub units: Units,
    /// Name used in error messages (usually the file name).
    pub source_name: String,
}

impl Default for CsvOptions {
    fn default() -> Self {
        CsvOptions {
            units: Units::MM_DEG,
            source_name: "<input>".into(),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Column {
    Coord(usize),
    Move,
    Tag,
    Speed,
    Ignored,
}

const COORD_NAMES: [&str; 6] = ["x", "y", "z", "u", "v", "w"];

struct Layout {
    columns: Vec<Column>,
    /// Per-coordinate SI factor.
    factors: [f64; 6],
    speed_factor: f64,
}

fn parse_err(opts: &CsvOptions, line: usize, column: usize, message: String) -> PathError {
    PathError::Parse {
        source_name: opts.source_name.clone(),
        line,
        column,
        message,
    }
}

fn default_layout(n_fields: usize, units: Units) -> Layout {
    let mut columns: Vec<Column> = (0..6).map(Column::Coord).collect();
    columns.extend([Column::Move, Column::Tag, Column::Speed]);
    columns.truncate(n_fields.max(6));
    let l = units.length.to_si_factor();
    let a = units.angle.to_si_factor();
    Layout {
        columns,
        factors: [l, l, l, a, a, a],
        speed_factor: l,
    }
}

fn header_layout(record: &csv::StringRecord, line: usize, opts: &CsvOptions) -> Result<Layout> {
    let mut layout = default_layout(0, opts.units);
    layout.columns.clear();
    let mut seen = [false; 6];
    for (idx, raw) in record.iter().enumerate() {
        let name = raw.trim().to_ascii_lowercase();
        let column = idx + 1;
        let (base, unit) = match name.split_once('_') {
            Some((b, u)) => (b.to_string(), Some(u.to_string())),
            None => (name.clone(), None),
        };
        let col = if let Some(k) = COORD_NAMES.iter().position(|c| *c == base) {
            if seen[k] {
                return Err(parse_err(
                    opts,
                    line,
                    column,
                    format!("column '{base}' appears twice"),
                ));
            }
            seen[k] = true;
            if let Some(unit) = unit {
                layout.factors[k] = if k < 3 {
                    unit.parse::<LengthUnit>()
                        .map_err(|e| parse_err(opts, line, column, e.to_string()))?
                        .to_si_factor()
                } else {
                    unit.parse::<AngleUnit>()
                        .map_err(|e| parse_err(opts, line, column, e.to_string()))?
                        .to_si_factor()
                };
            }
            Column::Coord(k)
        } else {
            match base.as_str() {
                "move" | "type" => Column::Move,
                "tag" | "tags" => Column::Tag,
                "speed" => {
                    if let Some(unit) = unit {
                        let length = unit.strip_suffix("_s").ok_or_else(|| {
                            parse_err(
                                opts,
                                line,
                                column,
                                format!("speed unit '{unit}' must be <length>_s, e.g. mm_s"),
                            )
                        })?;
                        layout.speed_factor = length
                            .parse::<LengthUnit>()
                            .map_err(|e| parse_err(opts, line, column, e.to_string()))?
                            .to_si_factor();
                    }
                    Column::Speed
                }
                "row" | "index" | "point" | "" => Column::Ignored,
                _ => {
                    return Err(parse_err(
                        opts,
                        line,
                        column,
                        format!(
                            "unknown column '{raw}' (expected x, y, z, u, v, w, move, tag, speed)"
                        ),
                    ));
                }
            }
        };
        layout.columns.push(col);
    }
    if let Some(k) = seen.iter().position(|s| !s) {
        return Err(parse_err(
            opts,
            line,
            1,
            format!("header has no '{}' column", COORD_NAMES[k]),
        ));
    }
    Ok(layout)
}

/// Parses a path CSV (see the module docs for the format).
///
/// # Errors
/// [`PathError::Parse`] (line and column of a malformed number, move type, too few or too
/// many fields), [`PathError::UnknownTag`], [`PathError::NonFinite`] (NaN or infinities) and
/// [`PathError::EmptyPath`].
///
/// # Example
/// ```
/// use robocal_pathregen::{CsvOptions, MoveType, Tag, parse_path_csv};
/// let text = "x,y,z,u,v,w,move,tag\n500,0,400,180,0,0,J,\n500,0,300,180,0,0,L,approach\n";
/// let path = parse_path_csv(text, &CsvOptions::default())?;
/// assert_eq!(path.len(), 2);
/// assert_eq!(path.waypoints[1].move_type, MoveType::Linear);
/// assert!(path.waypoints[1].has_tag(Tag::Approach));
/// assert!((path.waypoints[1].pose.translation.z - 0.3).abs() < 1e-12);
/// # Ok::<(), robocal_pathregen::PathError>(())
/// ```
pub fn parse_path_csv(text: &str, opts: &CsvOptions) -> Result<Path> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let mut layout: Option<Layout> = None;
    let mut waypoints = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line() as usize);
            parse_err(opts, line, 1, e.to_string())
        })?;
        let line = record.position().map_or(0, |p| p.line() as usize);
        if record.iter().all(|f| f.is_empty()) {
            continue;
        }
        if layout.is_none() {
            let first = record.get(0).unwrap_or("");
            if first.parse::<f64>().is_err() && !first.eq_ignore_ascii_case("nan") {
                layout = Some(header_layout(&record, line, opts)?);
                continue;
            }
            let columns = record.len();
            if !(6..=9).contains(&columns) {
                return Err(parse_err(
                    opts,
                    line,
                    columns.min(6) + 1,
                    format!(
                        "expected 6 to 9 fields x,y,z,u,v,w[,move][,tag][,speed], got {columns}"
                    ),
                ));
            }
            layout = Some(default_layout(9, opts.units));
        }
        let Some(layout) = layout.as_ref() else {
            continue;
        };
        waypoints.push(parse_record(&record, line, layout, opts)?);
    }
    if waypoints.is_empty() {
        return Err(PathError::EmptyPath {
            source_name: opts.source_name.clone(),
        });
    }
    Ok(Path { waypoints })
}

fn parse_record(
    record: &csv::StringRecord,
    line: usize,
    layout: &Layout,
    opts: &CsvOptions,
) -> Result<Waypoint> {
    if record.len() > layout.columns.len() {
        return Err(parse_err(
            opts,
            line,
            layout.columns.len() + 1,
            format!(
                "too many fields: expected at most {}, got {}",
                layout.columns.len(),
                record.len()
            ),
        ));
    }
    let mut coords = [f64::NAN; 6];
    let mut have = [false; 6];
    let mut move_type = MoveType::Linear;
    let mut tags = Vec::new();
    let mut speed = None;
    for (idx, field) in record.iter().enumerate() {
        let column = idx + 1;
        match layout.columns[idx] {
            Column::Coord(k) => {
                let value: f64 = field.parse().map_err(|_| {
                    parse_err(
                        opts,
                        line,
                        column,
                        format!("{} = '{field}' is not a number", COORD_NAMES[k]),
                    )
                })?;
                if !value.is_finite() {
                    return Err(PathError::NonFinite {
                        source_name: opts.source_name.clone(),
                        line,
                        column,
                        field: COORD_NAMES[k].to_string(),
                    });
                }
                coords[k] = value * layout.factors[k];
                have[k] = true;
            }
            Column::Move => {
                move_type = match field.to_ascii_lowercase().as_str() {
                    "" | "l" | "linear" | "movel" => MoveType::Linear,
                    "j" | "joint" | "movej" => MoveType::Joint,
                    _ => {
                        return Err(parse_err(
                            opts,
                            line,
                            column,
                            format!("unknown move type '{field}' (expected J or L)"),
                        ));
                    }
                }
            }
            Column::Tag => {
                for part in field.split('|').filter(|p| !p.trim().is_empty()) {
                    let tag = Tag::parse(part).ok_or_else(|| PathError::UnknownTag {
                        source_name: opts.source_name.clone(),
                        line,
                        column,
                        tag: part.trim().to_string(),
                    })?;
                    if !tags.contains(&tag) {
                        tags.push(tag);
                    }
                }
            }
            Column::Speed => {
                if field.is_empty() {
                    continue;
                }
                let value: f64 = field.parse().map_err(|_| {
                    parse_err(
                        opts,
                        line,
                        column,
                        format!("speed = '{field}' is not a number"),
                    )
                })?;
                if !value.is_finite() {
                    return Err(PathError::NonFinite {
                        source_name: opts.source_name.clone(),
                        line,
                        column,
                        field: "speed".into(),
                    });
                }
                if value <= 0.0 {
                    return Err(parse_err(
                        opts,
                        line,
                        column,
                        format!("speed must be positive, got {value}"),
                    ));
                }
                speed = Some(value * layout.speed_factor);
            }
            Column::Ignored => {}
        }
    }
    if let Some(k) = have.iter().position(|h| !h) {
        let column = layout
            .columns
            .iter()
            .position(|c| *c == Column::Coord(k))
            .map_or(record.len() + 1, |c| c + 1);
        return Err(parse_err(
            opts,
            line,
            column,
            format!("missing field {}", COORD_NAMES[k]),
        ));
    }
    Ok(Waypoint {
        pose: pose_from_xyzrpy(coords),
        move_type,
        tags,
        speed_m_s: speed,
    })
}

/// Writes a path as CSV with a unit-stating header (`x_mm,...,u_deg,...,move,tag,speed_mm_s`),
/// readable by [`parse_path_csv`].
pub fn path_to_csv(path: &Path, units: Units) -> String {
    let (lu, au) = unit_names(units);
    let mut out = format!("x_{lu},y_{lu},z_{lu},u_{au},v_{au},w_{au},move,tag,speed_{lu}_s\n");
    for w in &path.waypoints {
        let p = xyzrpy_from_pose(&w.pose);
        let l = units.length.to_si_factor();
        let a = units.angle.to_si_factor();
        let tags: Vec<&str> = w.tags.iter().map(|t| t.as_str()).collect();
        let speed = w.speed_m_s.map_or(String::new(), |s| format_number(s / l));
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{}\n",
            format_number(p[0] / l),
            format_number(p[1] / l),
            format_number(p[2] / l),
            format_number(p[3] / a),
            format_number(p[4] / a),
            format_number(p[5] / a),
            w.move_type.as_str(),
            tags.join("|"),
            speed
        ));
    }
    out
}

/// `("mm", "deg")` and so on.
pub(crate) fn unit_names(units: Units) -> (&'static str, &'static str) {
    let lu = match units.length {
        LengthUnit::M => "m",
        LengthUnit::Mm => "mm",
    };
    let au = match units.angle {
        AngleUnit::Rad => "rad",
        AngleUnit::Deg => "deg",
    };
    (lu, au)
}

/// Deterministic text for a number in output files: 12 significant digits (a nanometre on a
/// metre-sized cell in mm), no `-0`.
pub(crate) fn format_number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v.is_finite() {
            "0".into()
        } else {
            format!("{v}")
        };
    }
    let s = format!("{:.*e}", 11, v);
    // Shortest decimal form of the 12-digit rounding.
    let parsed: f64 = s.parse().unwrap_or(v);
    format!("{parsed}")
}
