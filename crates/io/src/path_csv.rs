//! The path CSV: reading (with line/column errors) and writing.
//!
//! # Format
//!
//! One waypoint per line, columns `x,y,z,u,v,w[,move][,tag][,speed]`:
//!
//! - `x, y, z`: position, `u, v, w`: roll-pitch-yaw with `R = Rz(w) Ry(v) Rx(u)` (the
//!   thesis's convention). Millimetres and degrees unless [`CsvOptions::units`] says otherwise.
//! - `move`: `J` (joint move) or `L` (linear move), case-insensitive; `joint` and `linear`
//!   are accepted too. Empty means `L`. The move type of waypoint `j` is the motion *into*
//!   `j` from `j - 1`; the first waypoint's move type is not used.
//! - `tag`: empty, or one or more of `approach`, `process`, `via` separated by `|`, for the
//!   segment into the waypoint.
//! - `speed`: optional, in length unit per second (mm/s by default).
//!
//! An optional header names the columns (in any order); a name may carry its unit as a
//! suffix (`x_mm`, `u_deg`, `speed_mm_s`, parsed by [`crate::split_unit`]), which then
//! overrides the default unit. A coordinate given twice (`x` and `x_m`) is an error naming
//! both columns. Columns named `row`, `index` or `point` are ignored (the thesis tables number
//! their rows). Blank lines and lines starting with `#` are skipped.

use robocal_kinematics::pose::{AngleUnit, LengthUnit, Units, pose_from_xyzrpy, xyzrpy_from_pose};
use robocal_pathregen::{MoveType, Path, Tag, Waypoint};

use crate::columns::{ColumnUnit, csv_error, split_unit};
use crate::error::{IoError, Result};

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
    /// `feasible` of a regenerated path: a row marked `false` is not a target.
    Feasible,
    Ignored,
}

const COORD_NAMES: [&str; 6] = ["x", "y", "z", "u", "v", "w"];

struct Layout {
    columns: Vec<Column>,
    /// Per-coordinate SI factor.
    factors: [f64; 6],
    speed_factor: f64,
}

fn parse_err(opts: &CsvOptions, line: usize, column: usize, message: String) -> IoError {
    IoError::Parse {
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

/// One cell of a header line: the name as written, its base name and unit suffix, and
/// where it stands (for errors).
struct HeaderCell<'a> {
    /// The cell as written, trimmed.
    raw: &'a str,
    /// The lower-case name without its unit suffix (`x` of `x_mm`).
    base: &'a str,
    /// The unit suffix, if any.
    unit: Option<ColumnUnit>,
    /// File line, 1-based.
    line: usize,
    /// Column, 1-based.
    column: usize,
}

impl HeaderCell<'_> {
    /// An error at this cell.
    fn error(&self, opts: &CsvOptions, message: String) -> IoError {
        parse_err(opts, self.line, self.column, message)
    }

    /// The error of a quantity given twice, first by the column named `first`.
    fn twice(&self, opts: &CsvOptions, first: &str) -> IoError {
        self.error(
            opts,
            format!(
                "columns '{first}' and '{}' both give {}: keep one",
                self.raw, self.base
            ),
        )
    }

    /// The error of a unit suffix `u` that does not fit the column's quantity (`kind`).
    fn wrong_unit(&self, opts: &CsvOptions, u: ColumnUnit, kind: &str) -> IoError {
        self.error(
            opts,
            format!(
                "column '{}': unit '{}' is not a unit of {kind}",
                self.raw,
                u.suffix()
            ),
        )
    }
}

/// The layout a header builds, column by column, with the columns seen so far (a quantity
/// may be given once).
struct HeaderLayout {
    /// The layout so far.
    layout: Layout,
    /// For each coordinate, the column that gave it (as written).
    seen: [Option<String>; 6],
    /// The column that gave the speed (as written).
    speed_seen: Option<String>,
}

impl HeaderLayout {
    /// Coordinate column `k` (`x` .. `w`): given once, with a length unit for `x, y, z` and
    /// an angle unit for `u, v, w`, which sets its SI factor.
    fn coordinate(&mut self, cell: &HeaderCell, k: usize, opts: &CsvOptions) -> Result<Column> {
        if let Some(first) = &self.seen[k] {
            return Err(cell.twice(opts, first));
        }
        self.seen[k] = Some(cell.raw.to_string());
        match (k < 3, cell.unit) {
            (_, None) => {}
            (true, Some(u @ ColumnUnit::Length(_))) | (false, Some(u @ ColumnUnit::Angle(_))) => {
                self.layout.factors[k] = u.si_factor();
            }
            (true, Some(u)) => return Err(cell.wrong_unit(opts, u, "length (m, mm)")),
            (false, Some(u)) => return Err(cell.wrong_unit(opts, u, "angle (rad, deg)")),
        }
        Ok(Column::Coord(k))
    }

    /// A column other than a coordinate: move, tag, speed (once, with a speed unit),
    /// feasible, or one that is ignored; any other name is an error listing the known ones.
    fn named(&mut self, cell: &HeaderCell, opts: &CsvOptions) -> Result<Column> {
        Ok(match cell.base {
            "move" | "type" if cell.unit.is_none() => Column::Move,
            "tag" | "tags" if cell.unit.is_none() => Column::Tag,
            "speed" => {
                if let Some(first) = &self.speed_seen {
                    return Err(cell.twice(opts, first));
                }
                self.speed_seen = Some(cell.raw.to_string());
                match cell.unit {
                    None => {}
                    Some(u @ ColumnUnit::Speed(_)) => self.layout.speed_factor = u.si_factor(),
                    Some(u) => return Err(cell.wrong_unit(opts, u, "speed (m_s, mm_s)")),
                }
                Column::Speed
            }
            "feasible" if cell.unit.is_none() => Column::Feasible,
            "row" | "index" | "point" | "reason" | "" => Column::Ignored,
            _ => {
                return Err(cell.error(
                    opts,
                    format!(
                        "unknown column '{}' (expected x, y, z, u, v, w, move, tag, speed; units as suffixes: x_mm, u_deg, speed_mm_s)",
                        cell.raw
                    ),
                ));
            }
        })
    }
}

/// The layout a header line gives: every column named, each coordinate once.
fn header_layout(record: &csv::StringRecord, line: usize, opts: &CsvOptions) -> Result<Layout> {
    let mut layout = default_layout(0, opts.units);
    layout.columns.clear();
    let mut header = HeaderLayout {
        layout,
        seen: Default::default(),
        speed_seen: None,
    };
    for (idx, raw) in record.iter().enumerate() {
        let name = raw.trim().to_ascii_lowercase();
        let (base, unit) = split_unit(&name);
        let cell = HeaderCell {
            raw: raw.trim(),
            base,
            unit,
            line,
            column: idx + 1,
        };
        let col = match COORD_NAMES.iter().position(|c| *c == base) {
            Some(k) => header.coordinate(&cell, k, opts)?,
            None => header.named(&cell, opts)?,
        };
        header.layout.columns.push(col);
    }
    if let Some(k) = header.seen.iter().position(Option::is_none) {
        return Err(parse_err(
            opts,
            line,
            1,
            format!("header has no '{}' column", COORD_NAMES[k]),
        ));
    }
    Ok(header.layout)
}

/// Parses a path CSV (see the module docs for the format).
///
/// # Errors
/// [`IoError::Parse`] (line and column of a malformed number, move type, too few or too
/// many fields), [`IoError::UnknownTag`], [`IoError::NonFinite`] (NaN or infinities) and
/// [`IoError::Empty`].
///
/// # Example
/// ```
/// use robocal_io::{CsvOptions, parse_path_csv};
/// use robocal_pathregen::{MoveType, Tag};
/// let text = "x,y,z,u,v,w,move,tag\n500,0,400,180,0,0,J,\n500,0,300,180,0,0,L,approach\n";
/// let path = parse_path_csv(text, &CsvOptions::default())?;
/// assert_eq!(path.len(), 2);
/// assert_eq!(path.waypoints[1].move_type, MoveType::Linear);
/// assert!(path.waypoints[1].has_tag(Tag::Approach));
/// assert!((path.waypoints[1].pose.translation.z - 0.3).abs() < 1e-12);
/// # Ok::<(), robocal_io::IoError>(())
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
        let record = record.map_err(|e| csv_error(&e, &opts.source_name))?;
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
                        "expected 6 to 9 fields `x,y,z,u,v,w[,move][,tag][,speed]`, got {columns}"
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
        return Err(IoError::Empty {
            source_name: opts.source_name.clone(),
            what: "the path has no waypoints".into(),
        });
    }
    Ok(Path::new(waypoints))
}

/// Where a field stands, for its errors: the file (by `opts`), its line and column.
#[derive(Clone, Copy)]
struct FieldAt<'a> {
    opts: &'a CsvOptions,
    line: usize,
    column: usize,
}

impl FieldAt<'_> {
    /// A parse error at this field.
    fn error(self, message: String) -> IoError {
        parse_err(self.opts, self.line, self.column, message)
    }

    /// The error of a non-finite value of the field named `field`.
    fn non_finite(self, field: &str) -> IoError {
        IoError::NonFinite {
            source_name: self.opts.source_name.clone(),
            line: self.line,
            column: self.column,
            field: field.to_string(),
        }
    }
}

/// What the fields of one record give, before it becomes a waypoint.
struct RecordFields {
    /// `x, y, z, u, v, w` in SI; NaN where not given.
    coords: [f64; 6],
    /// Which coordinates were given.
    have: [bool; 6],
    move_type: MoveType,
    tags: Vec<Tag>,
    /// m/s.
    speed: Option<f64>,
}

/// One data record as a waypoint: every field read by its column's kind, every coordinate
/// given.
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
    let mut fields = RecordFields {
        coords: [f64::NAN; 6],
        have: [false; 6],
        move_type: MoveType::Linear,
        tags: Vec::new(),
        speed: None,
    };
    for (idx, field) in record.iter().enumerate() {
        let at = FieldAt {
            opts,
            line,
            column: idx + 1,
        };
        match layout.columns[idx] {
            Column::Coord(k) => {
                fields.coords[k] = parse_coordinate(field, k, at)? * layout.factors[k];
                fields.have[k] = true;
            }
            Column::Move => {
                fields.move_type = MoveType::parse(field).ok_or_else(|| {
                    at.error(format!("unknown move type '{field}' (expected J or L)"))
                })?;
            }
            Column::Tag => parse_tags(field, at, &mut fields.tags)?,
            Column::Speed => {
                if let Some(value) = parse_speed(field, at)? {
                    fields.speed = Some(value * layout.speed_factor);
                }
            }
            Column::Feasible => check_feasible(field, at)?,
            Column::Ignored => {}
        }
    }
    if let Some(k) = fields.have.iter().position(|h| !h) {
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
        pose: pose_from_xyzrpy(fields.coords),
        move_type: fields.move_type,
        tags: fields.tags,
        speed_m_s: fields.speed,
        joints: None,
    })
}

/// Coordinate `k` (`x` .. `w`) in the file's unit: a finite number.
fn parse_coordinate(field: &str, k: usize, at: FieldAt) -> Result<f64> {
    let value: f64 = field
        .parse()
        .map_err(|_| at.error(format!("{} = '{field}' is not a number", COORD_NAMES[k])))?;
    if !value.is_finite() {
        return Err(at.non_finite(COORD_NAMES[k]));
    }
    Ok(value)
}

/// The tags of a `tag` field (`|`-separated, blanks skipped), added to `tags` once each.
fn parse_tags(field: &str, at: FieldAt, tags: &mut Vec<Tag>) -> Result<()> {
    for part in field.split('|').filter(|p| !p.trim().is_empty()) {
        let tag = Tag::parse(part).ok_or_else(|| IoError::UnknownTag {
            source_name: at.opts.source_name.clone(),
            line: at.line,
            column: at.column,
            tag: part.trim().to_string(),
        })?;
        if !tags.contains(&tag) {
            tags.push(tag);
        }
    }
    Ok(())
}

/// A `speed` field in the file's unit: `None` when empty, else a finite positive number.
fn parse_speed(field: &str, at: FieldAt) -> Result<Option<f64>> {
    if field.is_empty() {
        return Ok(None);
    }
    let value: f64 = field
        .parse()
        .map_err(|_| at.error(format!("speed = '{field}' is not a number")))?;
    if !value.is_finite() {
        return Err(at.non_finite("speed"));
    }
    if value <= 0.0 {
        return Err(at.error(format!("speed must be positive, got {value}")));
    }
    Ok(Some(value))
}

/// A `feasible` field of a regenerated path: empty or `true`; a row marked `false` is no
/// target and an error, as is any other value.
fn check_feasible(field: &str, at: FieldAt) -> Result<()> {
    match field.trim() {
        "" | "true" => Ok(()),
        "false" => Err(at.error(
            "the row is marked feasible = false: its pose was not reached and is not a target (fix or drop the row)".to_string(),
        )),
        other => Err(at.error(format!(
            "feasible = '{other}' (expected true or false)"
        ))),
    }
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

/// The unit names of `units` as they appear in headers: `("mm", "deg")` and so on.
pub fn unit_names(units: Units) -> (&'static str, &'static str) {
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
pub fn format_number(v: f64) -> String {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn error_of(text: &str) -> String {
        let opts = CsvOptions {
            source_name: "p.csv".into(),
            ..CsvOptions::default()
        };
        match parse_path_csv(text, &opts) {
            Ok(path) => panic!("{text:?} parsed: {path:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn bad_headers_name_the_column() {
        let cases = [
            (
                "x,y,z,u,v,w,x_m\n1,2,3,4,5,6,7\n",
                "p.csv:1:7: columns 'x' and 'x_m' both give x: keep one",
            ),
            (
                "x,y,z_deg,u,v,w\n1,2,3,4,5,6\n",
                "p.csv:1:3: column 'z_deg': unit 'deg' is not a unit of length (m, mm)",
            ),
            (
                "x,y,z,u,v,w_mm\n1,2,3,4,5,6\n",
                "p.csv:1:6: column 'w_mm': unit 'mm' is not a unit of angle (rad, deg)",
            ),
            (
                "x,y,z,u,v,w,speed_deg\n1,2,3,4,5,6,7\n",
                "p.csv:1:7: column 'speed_deg': unit 'deg' is not a unit of speed (m_s, mm_s)",
            ),
            (
                "x,y,z,u,v,w,speed_mm_s,speed\n1,2,3,4,5,6,1,1\n",
                "p.csv:1:8: columns 'speed_mm_s' and 'speed' both give speed: keep one",
            ),
            (
                "x,y,z,u,v,w,bogus\n1,2,3,4,5,6,7\n",
                "p.csv:1:7: unknown column 'bogus' (expected x, y, z, u, v, w, move, tag, speed",
            ),
            (
                "x,y,z,u,v\n1,2,3,4,5\n",
                "p.csv:1:1: header has no 'w' column",
            ),
        ];
        for (text, start) in cases {
            let msg = error_of(text);
            assert!(msg.starts_with(start), "{text:?}: {msg}");
        }
    }

    #[test]
    fn bad_fields_name_line_and_column() {
        let header = "x,y,z,u,v,w,move,tag,speed,feasible\n";
        let cases = [
            ("1,2,3,4,5,six,L,,,", "p.csv:2:6: w = 'six' is not a number"),
            (
                "1,2,3,4,5,6,Q,,,",
                "p.csv:2:7: unknown move type 'Q' (expected J or L)",
            ),
            (
                "1,2,3,4,5,6,L,,fast,",
                "p.csv:2:9: speed = 'fast' is not a number",
            ),
            (
                "1,2,3,4,5,6,L,,-3,",
                "p.csv:2:9: speed must be positive, got -3",
            ),
            (
                "1,2,3,4,5,6,L,,,false",
                "p.csv:2:10: the row is marked feasible = false",
            ),
            (
                "1,2,3,4,5,6,L,,,maybe",
                "p.csv:2:10: feasible = 'maybe' (expected true or false)",
            ),
            ("1,2,3,4,5", "p.csv:2:6: missing field w"),
            (
                "1,2,3,4,5,6,L,,,,7",
                "p.csv:2:11: too many fields: expected at most 10, got 11",
            ),
        ];
        for (row, start) in cases {
            let text = format!("{header}{row}\n");
            let msg = error_of(&text);
            assert!(msg.starts_with(start), "{row:?}: {msg}");
        }
        for (row, field) in [
            ("1,2,inf,4,5,6,L,,,", "z"),
            ("1,2,3,4,5,6,L,,NaN,", "speed"),
        ] {
            let opts = CsvOptions::default();
            let err = parse_path_csv(&format!("{header}{row}\n"), &opts).unwrap_err();
            assert!(
                matches!(&err, IoError::NonFinite { field: f, line: 2, .. } if f == field),
                "{row:?}: {err:?}"
            );
        }
        let err = parse_path_csv(
            &format!("{header}1,2,3,4,5,6,L,via|bogus,,\n"),
            &CsvOptions::default(),
        )
        .unwrap_err();
        assert!(
            matches!(&err, IoError::UnknownTag { tag, line: 2, column: 8, .. } if tag == "bogus"),
            "{err:?}"
        );
    }

    #[test]
    fn fields_in_the_header_units_become_si() {
        let text =
            "x_m,y,z,u_rad,v,w,move,tag,speed_m_s\n0.5,0,400,1,0,90,J,approach|approach,0.25\n";
        let path = parse_path_csv(text, &CsvOptions::default()).unwrap();
        let w = &path.waypoints[0];
        let p = xyzrpy_from_pose(&w.pose);
        assert!(
            (p[0] - 0.5).abs() < 1e-12 && (p[2] - 0.4).abs() < 1e-12,
            "{p:?}"
        );
        assert!((p[3] - 1.0).abs() < 1e-12 && (p[5] - 90f64.to_radians()).abs() < 1e-12);
        assert_eq!(w.move_type, MoveType::Joint);
        assert_eq!(w.tags, vec![Tag::Approach]);
        assert_eq!(w.speed_m_s, Some(0.25));
    }
}
