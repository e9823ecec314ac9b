//! Tool-calibration poses CSV: one row per robot pose in which the tool tip touches one fixed
//! point (or, for the 5- and 6-point methods, was moved from it along the tool's z or x).
//!
//! Two layouts, told apart by the header:
//!
//! - joint readings `q1,...,qn` as the controller shows them (angles in `angle` unless a
//!   column says `_deg` / `_rad`; the caller maps them through the robot model's controller
//!   convention and forward kinematics);
//! - flange poses `x,y,z,u,v,w` in the robot base frame as the controller prints them
//!   (lengths in mm unless a column says `_m`, angles in `angle`, `R = Rz(w) Ry(v) Rx(u)`).
//!
//! An optional `role` column says `point` (the default, also for an empty cell), `z` or `x`.

use nalgebra::Isometry3;
use robocal_kinematics::pose::{AngleUnit, LengthUnit, Units, pose_from_xyzrpy};
use robocal_registration::{MAX_TCP_POSES, TcpRole};

use crate::columns::{Quantity, ResolvedColumn, TextTable, find_column};
use crate::error::{IoError, Result};

/// What one row of a poses file measured.
#[derive(Debug, Clone, PartialEq)]
pub enum FlangeReading {
    /// Joint values as the controller shows them (SI: radians).
    Joints(Vec<f64>),
    /// The flange in the robot base frame (SI: metres).
    Pose(Isometry3<f64>),
}

/// One row of a poses file.
#[derive(Debug, Clone, PartialEq)]
pub struct TcpPoseRow {
    /// File line, 1-based.
    pub line: usize,
    /// The row's role.
    pub role: TcpRole,
    /// What it measured.
    pub reading: FlangeReading,
}

/// A parsed poses file.
#[derive(Debug, Clone, PartialEq)]
pub struct TcpPoses {
    /// The file as named in messages.
    pub source_name: String,
    /// The rows, in file order.
    pub rows: Vec<TcpPoseRow>,
    /// `Some(n)` when the file gives `n` joint readings per row, `None` for flange poses.
    pub joint_count: Option<usize>,
}

const POSE_COLUMNS: [(&str, Quantity); 6] = [
    ("x", Quantity::Length),
    ("y", Quantity::Length),
    ("z", Quantity::Length),
    ("u", Quantity::Angle),
    ("v", Quantity::Angle),
    ("w", Quantity::Angle),
];

/// Parses a tool-calibration poses CSV (see the module docs); `angle` is the unit of angle
/// columns without a suffix; `source` names the file in errors.
///
/// # Errors
/// [`IoError::Parse`] / [`IoError::NonFinite`] naming line and column: a header with both or
/// neither layout, joint columns not numbered `q1..qn` without gaps, an unknown role, a cell
/// that is not a number; [`IoError::Empty`] without rows or beyond
/// `robocal_registration::MAX_TCP_POSES` rows.
///
/// ```
/// use robocal_io::{FlangeReading, parse_tcp_poses_csv};
/// use robocal_kinematics::pose::AngleUnit;
/// let p = parse_tcp_poses_csv("q1,q2,role\n10,20,point\n11,21,z\n", AngleUnit::Deg, "p.csv")?;
/// assert_eq!(p.joint_count, Some(2));
/// assert_eq!(p.rows[1].line, 3);
/// assert!(matches!(&p.rows[0].reading, FlangeReading::Joints(q) if (q[1] - 20f64.to_radians()).abs() < 1e-15));
/// # Ok::<(), robocal_io::IoError>(())
/// ```
pub fn parse_tcp_poses_csv(text: &str, angle: AngleUnit, source: &str) -> Result<TcpPoses> {
    let table = TextTable::parse(text, source)?;
    let units = Units {
        length: LengthUnit::Mm,
        angle,
    };
    let layout = pose_layout(&table, units, source)?;
    check_row_count(&table, source)?;
    let mut rows = Vec::with_capacity(table.rows.len());
    for (r, (line, cells)) in table.rows.iter().enumerate() {
        rows.push(TcpPoseRow {
            line: *line,
            role: row_role(&layout, *line, cells, source)?,
            reading: row_reading(&table, &layout, r)?,
        });
    }
    Ok(TcpPoses {
        source_name: source.to_string(),
        rows,
        joint_count: layout.pose.is_none().then_some(layout.joints.len()),
    })
}

/// A parse error in `source` at `line` and `column`.
fn parse_error(source: &str, line: usize, column: usize, message: String) -> IoError {
    IoError::Parse {
        source_name: source.to_string(),
        line,
        column,
        message,
    }
}

/// The columns of a poses file: joint readings or a flange pose, and the role.
struct PoseLayout {
    /// `q1..qn` (empty for flange poses).
    joints: Vec<ResolvedColumn>,
    /// `x, y, z, u, v, w` of flange poses (`None` for joint readings).
    pose: Option<Vec<ResolvedColumn>>,
    /// The `role` column, if any.
    role: Option<usize>,
}

/// The layout the header gives: joint columns or flange pose columns, not both and not
/// neither.
fn pose_layout(table: &TextTable, units: Units, source: &str) -> Result<PoseLayout> {
    let header_line = table.header_line;
    let joints = joint_columns(table, units, source)?;
    let x = find_column(
        &table.headers,
        "x",
        Quantity::Length,
        units,
        source,
        header_line,
    )?;
    let pose = match (&x, joints.is_empty()) {
        (Some(_), false) => {
            return Err(parse_error(
                source,
                header_line,
                1,
                "the header has both joint readings (q1..) and flange poses (x,y,z,u,v,w); \
                 give one"
                    .into(),
            ));
        }
        (None, true) => {
            return Err(parse_error(
                source,
                header_line,
                1,
                format!(
                    "expected joint columns q1..qn or flange pose columns x,y,z,u,v,w (found: {})",
                    table.headers.join(",")
                ),
            ));
        }
        (Some(_), true) => Some(table.resolve(&POSE_COLUMNS, units)?),
        (None, false) => None,
    };
    let role = table
        .headers
        .iter()
        .position(|h| h.trim().eq_ignore_ascii_case("role"));
    Ok(PoseLayout { joints, pose, role })
}

/// The joint columns `q1, q2, ...` in order; a `q` column beyond them (a gap, or `q0`) is an
/// error.
fn joint_columns(table: &TextTable, units: Units, source: &str) -> Result<Vec<ResolvedColumn>> {
    let header_line = table.header_line;
    let mut joints = Vec::new();
    while let Some(c) = find_column(
        &table.headers,
        &format!("q{}", joints.len() + 1),
        Quantity::Angle,
        units,
        source,
        header_line,
    )? {
        joints.push(c);
    }
    for (index, raw) in table.headers.iter().enumerate() {
        let name = raw.trim().to_ascii_lowercase();
        let (base, _) = crate::columns::split_unit(&name);
        if let Some(k) = base.strip_prefix('q').and_then(|k| k.parse::<usize>().ok())
            && (k == 0 || k > joints.len())
        {
            return Err(parse_error(
                source,
                header_line,
                index + 1,
                format!(
                    "column '{}': joint columns are q1..qn without gaps (found q1..q{})",
                    raw.trim(),
                    joints.len()
                ),
            ));
        }
    }
    Ok(joints)
}

/// At least one row, at most `MAX_TCP_POSES`.
fn check_row_count(table: &TextTable, source: &str) -> Result<()> {
    if table.rows.is_empty() {
        return Err(IoError::Empty {
            source_name: source.to_string(),
            what: "no poses".into(),
        });
    }
    if table.rows.len() > MAX_TCP_POSES {
        return Err(IoError::Empty {
            source_name: source.to_string(),
            what: format!(
                "{} poses, more than the {MAX_TCP_POSES} a tool calibration takes",
                table.rows.len()
            ),
        });
    }
    Ok(())
}

/// The role of a row (file line `line`): its `role` cell, `point` when empty or without a
/// role column.
fn row_role(layout: &PoseLayout, line: usize, cells: &[String], source: &str) -> Result<TcpRole> {
    let Some(c) = layout.role else {
        return Ok(TcpRole::Point);
    };
    let cell = cells.get(c).map_or("", |s| s.trim());
    if cell.is_empty() {
        Ok(TcpRole::Point)
    } else {
        cell.parse::<TcpRole>()
            .map_err(|e| parse_error(source, line, c + 1, format!("role: {e}")))
    }
}

/// What row `r` (0-based) measured, SI: the flange pose or the joint readings.
fn row_reading(table: &TextTable, layout: &PoseLayout, r: usize) -> Result<FlangeReading> {
    Ok(match &layout.pose {
        Some(columns) => {
            let v = columns
                .iter()
                .map(|c| table.si(r, c))
                .collect::<Result<Vec<f64>>>()?;
            FlangeReading::Pose(pose_from_xyzrpy([v[0], v[1], v[2], v[3], v[4], v[5]]))
        }
        None => FlangeReading::Joints(
            layout
                .joints
                .iter()
                .map(|c| table.si(r, c))
                .collect::<Result<Vec<f64>>>()?,
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flange_poses_in_mm_and_degrees() {
        let p = parse_tcp_poses_csv(
            "# pointer\nx,y,z,u,v,w,role\n500,0,300,180,0,0,\n500,0,400,180,0,0,z\n",
            AngleUnit::Deg,
            "t.csv",
        )
        .unwrap();
        assert_eq!(p.joint_count, None);
        assert_eq!(p.rows.len(), 2);
        assert_eq!((p.rows[0].line, p.rows[0].role), (3, TcpRole::Point));
        assert_eq!((p.rows[1].line, p.rows[1].role), (4, TcpRole::Z));
        let FlangeReading::Pose(pose) = &p.rows[1].reading else {
            panic!("{:?}", p.rows[1]);
        };
        assert!((pose.translation.vector.z - 0.4).abs() < 1e-15);
        assert!((pose.rotation.angle() - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn bad_files_name_line_and_column() {
        let cases = [
            ("q1,q2,x\n1,2,3\n", "t.csv:1:1: the header has both"),
            ("a,b\n1,2\n", "t.csv:1:1: expected joint columns"),
            (
                "q1,q3\n1,2\n",
                "t.csv:1:2: column 'q3': joint columns are q1..qn",
            ),
            (
                "q1,role\n1,y\n",
                "t.csv:2:2: role: unknown role 'y' (expected point, z or x)",
            ),
            (
                "x,y,z,u,v,w\n1,2,3,4,5,six\n",
                "t.csv:2:6: w = 'six' is not a number",
            ),
            ("x,y,z,u,v\n1,2,3,4,5\n", "t.csv:1:1: no column 'w'"),
            ("q1\n", "t.csv: no poses"),
        ];
        for (text, start) in cases {
            let msg = parse_tcp_poses_csv(text, AngleUnit::Deg, "t.csv")
                .unwrap_err()
                .to_string();
            assert!(msg.starts_with(start), "{text:?}: {msg}");
        }
    }
}
