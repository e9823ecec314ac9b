//! Transform JSON files: a 4x4 homogeneous matrix (translation in metres) that says which
//! frames it maps.
//!
//! ```json
//! {"frame": {"to": "base", "from": "object"}, "units": "m",
//!  "matrix": [[1, 0, 0, 0.5], [0, 1, 0, 0], [0, 0, 1, 0.2], [0, 0, 0, 1]]}
//! ```
//!
//! `to_from_from`: a pose `P` in the `from` frame is `M * P` in the `to` frame. The frames:
//! `base` (the robot base frame), `object` (a work-object frame, the frame of a path written
//! against it), `real` / `virtual` (the measured and the CAD work object). What the tools
//! write:
//!
//! - `robocal register`: `base_from_object`, `{"to": "base", "from": "object"}`;
//! - `robocal compose`: the base-frame correction `C = base_from_real * inverse(base_from_virtual)`,
//!   `{"to": "base", "from": "base"}` with `"kind": "base_correction"`: a pose of the CAD
//!   program in the base frame, `V`, becomes `C * V`, the pose on the real object, also in the
//!   base frame.
//!
//! A file without `frame` (just `{"matrix": ...}`, the form robot-program tools exchange) is
//! read as an undeclared base-frame correction. A file written by older versions of
//! `compose` (`"frames": "real_from_virtual"`) is read with those frames, so it is refused
//! where a base-frame correction is needed.

use nalgebra::Matrix4;
use robocal_registration::AffineTransform;

use crate::error::{IoError, Result};

/// A frame a transform file names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameName {
    /// The robot base frame.
    Base,
    /// A work-object frame (the frame of a path written against the work object).
    Object,
    /// The real (measured) work object.
    Real,
    /// The virtual (CAD) work object.
    Virtual,
}

impl FrameName {
    /// Every frame name.
    pub const ALL: [FrameName; 4] = [
        FrameName::Base,
        FrameName::Object,
        FrameName::Real,
        FrameName::Virtual,
    ];

    /// The name as written in files.
    pub fn as_str(self) -> &'static str {
        match self {
            FrameName::Base => "base",
            FrameName::Object => "object",
            FrameName::Real => "real",
            FrameName::Virtual => "virtual",
        }
    }

    /// The frame of its written name.
    pub fn parse(text: &str) -> Option<FrameName> {
        FrameName::ALL
            .into_iter()
            .find(|f| f.as_str() == text.trim())
    }
}

impl std::fmt::Display for FrameName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Which frames a transform maps: a pose in `from` becomes a pose in `to`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TransformFrames {
    /// The frame the result is in.
    pub to: FrameName,
    /// The frame the input is in.
    pub from: FrameName,
}

impl TransformFrames {
    /// `base_from_object`, what `register` writes.
    pub const BASE_FROM_OBJECT: TransformFrames = TransformFrames {
        to: FrameName::Base,
        from: FrameName::Object,
    };
    /// The base-frame correction, what `compose` writes (`real = C * virtual`, both in base).
    pub const BASE_CORRECTION: TransformFrames = TransformFrames {
        to: FrameName::Base,
        from: FrameName::Base,
    };
}

impl std::fmt::Display for TransformFrames {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} -> {}", self.from, self.to)
    }
}

/// A parsed transform file.
#[derive(Debug, Clone, PartialEq)]
pub struct TransformFile {
    /// The declared frames; `None` for the undeclared form `{"matrix": ...}`.
    pub frames: Option<TransformFrames>,
    /// The matrix, translation in metres.
    pub matrix: Matrix4<f64>,
    /// The name of the source in messages.
    pub source_name: String,
}

impl TransformFile {
    /// The frames, an undeclared file counting as a base-frame correction.
    pub fn frames_or_correction(&self) -> TransformFrames {
        self.frames.unwrap_or(TransformFrames::BASE_CORRECTION)
    }

    /// Checks that the file maps one of `fits`; `purpose` says what it is for in the
    /// message (`"a path in the robot base frame"`). An undeclared file fits when
    /// `accept_undeclared` (the caller knows the frames from the flag that named the file) or
    /// when `fits` contains the base-frame correction.
    ///
    /// # Errors
    /// [`IoError::FrameMismatch`] naming the declared and the expected frames.
    pub fn require(
        &self,
        fits: &[TransformFrames],
        purpose: &str,
        accept_undeclared: bool,
    ) -> Result<()> {
        let ok = match self.frames {
            None => accept_undeclared || fits.contains(&TransformFrames::BASE_CORRECTION),
            Some(f) => fits.contains(&f),
        };
        if ok {
            return Ok(());
        }
        let declared = match self.frames {
            Some(f) => f.to_string(),
            None => "undeclared frames (read as a base-frame correction, base -> base)".into(),
        };
        Err(IoError::FrameMismatch {
            source_name: self.source_name.clone(),
            declared,
            expected: fits
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(" or "),
            purpose: purpose.to_string(),
        })
    }

    /// The matrix as a frame-tagged affine transform.
    ///
    /// # Errors
    /// [`IoError::Registration`] when the matrix is not a proper transform (singular, last
    /// row not `0 0 0 1`, not finite).
    pub fn affine<To, From>(&self) -> Result<AffineTransform<To, From>> {
        AffineTransform::from_matrix4(&self.matrix).map_err(|e| IoError::Registration {
            source_name: self.source_name.clone(),
            reason: format!("\"matrix\": {e}"),
        })
    }
}

fn transform_err(source: &str, reason: impl Into<String>) -> IoError {
    IoError::Transform {
        source_name: source.to_string(),
        reason: reason.into(),
    }
}

/// Parses a transform JSON document (see the module docs); `source` names it in errors.
///
/// # Errors
/// [`IoError::Transform`] naming the line and column of bad JSON, or the entry at fault
/// (`"matrix"[1][2] is not a number`, an unknown frame, units other than `m`).
///
/// ```
/// use robocal_io::{TransformFrames, parse_transform_json};
/// let t = parse_transform_json(
///     r#"{"frame": {"to": "base", "from": "object"}, "units": "m",
///         "matrix": [[1,0,0,0.5],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}"#, "t.json")?;
/// assert_eq!(t.frames, Some(TransformFrames::BASE_FROM_OBJECT));
/// assert!(t.require(&[TransformFrames::BASE_CORRECTION], "a base-frame path", false).is_err());
/// # Ok::<(), robocal_io::IoError>(())
/// ```
pub fn parse_transform_json(text: &str, source: &str) -> Result<TransformFile> {
    let doc: serde_json::Value = serde_json::from_str(text).map_err(|e| {
        transform_err(
            source,
            format!("line {}, column {}: {e}", e.line(), e.column()),
        )
    })?;
    let m = matrix_of(&doc, source)?;
    if let Some(units) = doc.get("units")
        && units.as_str() != Some("m")
    {
        return Err(transform_err(
            source,
            format!("\"units\" is {units}, expected \"m\" (the matrix translation is in metres)"),
        ));
    }
    Ok(TransformFile {
        frames: frames_of(&doc, source)?,
        matrix: m,
        source_name: source.to_string(),
    })
}

/// The document's `"matrix"`: 4 rows of 4 numbers.
fn matrix_of(doc: &serde_json::Value, source: &str) -> Result<Matrix4<f64>> {
    let rows = doc
        .get("matrix")
        .and_then(|m| m.as_array())
        .ok_or_else(|| transform_err(source, "no \"matrix\" array (a 4x4 matrix, metres)"))?;
    if rows.len() != 4 {
        return Err(transform_err(
            source,
            format!("\"matrix\" has {} rows, expected 4", rows.len()),
        ));
    }
    let mut m = Matrix4::zeros();
    for (r, row) in rows.iter().enumerate() {
        let row = row.as_array().filter(|a| a.len() == 4).ok_or_else(|| {
            transform_err(
                source,
                format!("\"matrix\"[{r}] is not a list of 4 numbers"),
            )
        })?;
        for (c, v) in row.iter().enumerate() {
            m[(r, c)] = v.as_f64().ok_or_else(|| {
                transform_err(source, format!("\"matrix\"[{r}][{c}] is not a number"))
            })?;
        }
    }
    Ok(m)
}

/// The frames the document names: `"frame": {"to", "from"}`, or the older `compose` output's
/// `"frames": "real_from_virtual"`; `None` when it names none.
fn frames_of(doc: &serde_json::Value, source: &str) -> Result<Option<TransformFrames>> {
    let frame_name = |v: Option<&serde_json::Value>, key: &str| -> Result<FrameName> {
        let text = v
            .and_then(|v| v.as_str())
            .ok_or_else(|| transform_err(source, format!("\"frame\" has no \"{key}\" string")))?;
        FrameName::parse(text).ok_or_else(|| {
            transform_err(
                source,
                format!(
                    "\"frame\".\"{key}\" is '{text}', expected one of base, object, real, virtual"
                ),
            )
        })
    };
    Ok(if let Some(f) = doc.get("frame") {
        Some(TransformFrames {
            to: frame_name(f.get("to"), "to")?,
            from: frame_name(f.get("from"), "from")?,
        })
    } else if let Some(legacy) = doc.get("frames").and_then(|f| f.as_str()) {
        // Older `compose` output: "real_from_virtual".
        let (to, from) = legacy.split_once("_from_").ok_or_else(|| {
            transform_err(
                source,
                format!("\"frames\" is '{legacy}', expected TO_from_FROM"),
            )
        })?;
        let name = |t: &str| {
            FrameName::parse(t)
                .ok_or_else(|| transform_err(source, format!("\"frames\": unknown frame '{t}'")))
        };
        Some(TransformFrames {
            to: name(to)?,
            from: name(from)?,
        })
    } else {
        None
    })
}

/// A 4x4 matrix as nested rows, for JSON.
pub fn matrix_rows(m: &Matrix4<f64>) -> Vec<[f64; 4]> {
    (0..4)
        .map(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)], m[(r, 3)]])
        .collect()
}

/// The JSON document of a transform: `frame`, `units` (`m`), `kind` (for the base-frame
/// correction), `matrix`, then the entries of `extra` (diagnostics), pretty-printed with a
/// final newline. Readable by [`parse_transform_json`].
pub fn transform_json(
    frames: TransformFrames,
    matrix: &Matrix4<f64>,
    extra: serde_json::Map<String, serde_json::Value>,
) -> String {
    let mut doc = serde_json::Map::new();
    doc.insert(
        "frame".into(),
        serde_json::json!({"to": frames.to.as_str(), "from": frames.from.as_str()}),
    );
    doc.insert("units".into(), "m".into());
    if frames == TransformFrames::BASE_CORRECTION {
        doc.insert("kind".into(), "base_correction".into());
        doc.insert(
            "maps".into(),
            "real = C * virtual, both poses in the robot base frame".into(),
        );
    }
    doc.insert("matrix".into(), serde_json::json!(matrix_rows(matrix)));
    for (k, v) in extra {
        doc.entry(k).or_insert(v);
    }
    serde_json::to_string_pretty(&serde_json::Value::Object(doc))
        .map_or_else(|e| format!("{{\"error\": \"{e}\"}}\n"), |s| s + "\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_frames() {
        let m = Matrix4::new(
            0.0, -1.0, 0.0, 0.5, 1.0, 0.0, 0.0, -0.25, 0.0, 0.0, 1.0, 0.125, 0.0, 0.0, 0.0, 1.0,
        );
        for frames in [
            TransformFrames::BASE_FROM_OBJECT,
            TransformFrames::BASE_CORRECTION,
        ] {
            let text = transform_json(frames, &m, serde_json::Map::new());
            let back = parse_transform_json(&text, "t.json").unwrap();
            assert_eq!(back.frames, Some(frames));
            assert_eq!(back.matrix, m);
        }
        let old = parse_transform_json(
            "{\"matrix\": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}",
            "o.json",
        )
        .unwrap();
        assert_eq!(old.frames, None);
        assert_eq!(old.frames_or_correction(), TransformFrames::BASE_CORRECTION);
        old.require(
            &[TransformFrames::BASE_CORRECTION],
            "a base-frame path",
            false,
        )
        .unwrap();
        let legacy = parse_transform_json(
            "{\"frames\": \"real_from_virtual\", \"matrix\": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}",
            "rv.json",
        )
        .unwrap();
        let err = legacy
            .require(
                &[TransformFrames::BASE_CORRECTION],
                "a path in the robot base frame",
                false,
            )
            .unwrap_err();
        assert_eq!(
            err.to_string(),
            "rv.json: the transform maps virtual -> real, but a path in the robot base frame needs base -> base"
        );
    }

    #[test]
    fn bad_documents_name_the_entry() {
        for (text, needle) in [
            ("{\"matrix\": [[1,0,0,0]", "line 1"),
            ("{}", "no \"matrix\""),
            (
                "{\"matrix\": [[1,0,0,0],[0,1,\"a\",0],[0,0,1,0],[0,0,0,1]]}",
                "\"matrix\"[1][2]",
            ),
            (
                "{\"units\": \"mm\", \"matrix\": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}",
                "expected \"m\"",
            ),
            (
                "{\"frame\": {\"to\": \"world\", \"from\": \"base\"}, \"matrix\": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}",
                "'world'",
            ),
        ] {
            let err = parse_transform_json(text, "t.json")
                .unwrap_err()
                .to_string();
            assert!(err.starts_with("t.json: ") && err.contains(needle), "{err}");
        }
    }
}
