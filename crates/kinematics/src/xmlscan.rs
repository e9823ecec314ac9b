//! A small, bounded pre-scan of a URDF document, run before the XML parser.
//!
//! `urdf-rs` reports neither lines nor columns, and the XML stack under it recurses per
//! nesting level (a document nested 20,000 levels deep overflows the stack after quadratic
//! time). This scanner walks the text once, iteratively, in linear time. It
//!
//! - refuses documents larger than [`MAX_URDF_BYTES`] and nesting deeper than
//!   [`MAX_XML_DEPTH`], with the line and column where the limit was crossed;
//! - checks that tags are balanced (an end tag that does not close the open element is an
//!   error at its position);
//! - records the position of every top-level `<link>` and `<joint>` element, the joint type,
//!   and whether each joint has a `<limit>` child, so that model errors can point at the
//!   element at fault.
//!
//! It is not a validating XML parser: everything it does not need (attribute syntax beyond
//! quoting, entities, namespaces) is left to the real parser that runs after it.

/// Largest URDF document accepted, in bytes (16 MiB). Real robot descriptions are far below
/// (a 7-axis arm with meshes referenced by name is around 50 kB).
pub const MAX_URDF_BYTES: usize = 16 * 1024 * 1024;

/// Deepest element nesting accepted. A URDF needs four levels (`robot/joint/limit`, or
/// `robot/link/visual/geometry/mesh`: five); vendor extensions (`gazebo`, `transmission`)
/// add a few more.
pub const MAX_XML_DEPTH: usize = 64;

/// A 1-based line and column (columns count characters, not bytes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Position {
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1, in characters.
    pub column: usize,
}

/// A `<link>` directly under `<robot>`.
#[derive(Debug, Clone)]
pub struct ScannedLink {
    /// Its `name` attribute (empty when absent).
    pub name: String,
    /// Where its start tag begins.
    pub at: Position,
}

/// A `<joint>` directly under `<robot>`.
#[derive(Debug, Clone)]
pub struct ScannedJoint {
    /// Its `name` attribute (empty when absent).
    pub name: String,
    /// Its `type` attribute (empty when absent).
    pub kind: String,
    /// Where its start tag begins.
    pub at: Position,
    /// Whether it has a `<limit>` child element.
    pub has_limit: bool,
}

/// What the scan found.
#[derive(Debug, Clone, Default)]
pub struct Scan {
    /// Top-level links in document order.
    pub links: Vec<ScannedLink>,
    /// Top-level joints in document order.
    pub joints: Vec<ScannedJoint>,
}

impl Scan {
    /// The position of the link named `name`, if the scan saw it.
    pub fn link_at(&self, name: &str) -> Option<Position> {
        self.links.iter().find(|l| l.name == name).map(|l| l.at)
    }

    /// The scanned joint named `name`, if any.
    pub fn joint(&self, name: &str) -> Option<&ScannedJoint> {
        self.joints.iter().find(|j| j.name == name)
    }
}

/// How many numbers the numeric attribute `key` of a URDF element `element` holds, `None`
/// when it is not numeric.
fn numeric_attribute(element: &str, key: &str) -> Option<usize> {
    Some(match (element, key) {
        ("origin", "xyz" | "rpy") | ("axis", "xyz") | ("box", "size") | ("mesh", "scale") => 3,
        ("color", "rgba") => 4,
        ("limit", "lower" | "upper" | "effort" | "velocity")
        | ("dynamics", "damping" | "friction")
        | ("mass", "value")
        | ("inertia", "ixx" | "ixy" | "ixz" | "iyy" | "iyz" | "izz")
        | ("cylinder" | "capsule", "radius" | "length")
        | ("sphere", "radius")
        | ("mimic", "multiplier" | "offset")
        | (
            "safety_controller",
            "soft_lower_limit" | "soft_upper_limit" | "k_position" | "k_velocity",
        )
        | ("calibration", "rising" | "falling") => 1,
        _ => return None,
    })
}

/// A numeric attribute of a link or joint must hold its count of finite numbers (`xyz="0 0
/// 0.1"`); the error names the attribute, its element and its position.
fn check_number_attribute(
    element: &str,
    key: &str,
    value: &str,
    at: Position,
) -> Result<(), ScanError> {
    let Some(count) = numeric_attribute(element, key) else {
        return Ok(());
    };
    let parts: Vec<&str> = value.split_ascii_whitespace().collect();
    for part in &parts {
        match part.parse::<f64>() {
            Ok(v) if v.is_finite() => {}
            Ok(_) => {
                return Err(fail(
                    at,
                    format!("attribute '{key}' of <{element}>: '{part}' is not a finite number"),
                ));
            }
            Err(_) => {
                return Err(fail(
                    at,
                    format!("attribute '{key}' of <{element}>: '{part}' is not a number"),
                ));
            }
        }
    }
    if parts.len() != count {
        return Err(fail(
            at,
            format!(
                "attribute '{key}' of <{element}> holds {} numbers, expected {count} ('{value}')",
                parts.len()
            ),
        ));
    }
    Ok(())
}

/// Why the scan refused the document.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScanError {
    /// Where (1-based).
    pub at: Position,
    /// What is wrong.
    pub message: String,
}

struct Cursor<'a> {
    bytes: &'a [u8],
    i: usize,
    line: usize,
    column: usize,
}

impl Cursor<'_> {
    fn pos(&self) -> Position {
        Position {
            line: self.line,
            column: self.column,
        }
    }

    fn peek(&self) -> Option<u8> {
        self.bytes.get(self.i).copied()
    }

    fn starts_with(&self, s: &[u8]) -> bool {
        self.bytes[self.i..].starts_with(s)
    }

    fn bump(&mut self) -> Option<u8> {
        let b = self.peek()?;
        self.i += 1;
        if b == b'\n' {
            self.line += 1;
            self.column = 1;
        } else if b & 0xC0 != 0x80 {
            // Count characters: UTF-8 continuation bytes do not start a column.
            self.column += 1;
        }
        Some(b)
    }

    fn skip(&mut self, n: usize) {
        for _ in 0..n {
            self.bump();
        }
    }

    /// Advances past the next occurrence of `end`; false when the text ends first.
    fn skip_past(&mut self, end: &[u8]) -> bool {
        while self.i < self.bytes.len() {
            if self.starts_with(end) {
                self.skip(end.len());
                return true;
            }
            self.bump();
        }
        false
    }

    fn name(&mut self) -> String {
        let start = self.i;
        while let Some(b) = self.peek() {
            if b.is_ascii_whitespace() || matches!(b, b'>' | b'/' | b'=' | b'<') {
                break;
            }
            self.bump();
        }
        String::from_utf8_lossy(&self.bytes[start..self.i]).into_owned()
    }

    fn skip_ws(&mut self) {
        while self.peek().is_some_and(|b| b.is_ascii_whitespace()) {
            self.bump();
        }
    }
}

fn fail(at: Position, message: impl Into<String>) -> ScanError {
    ScanError {
        at,
        message: message.into(),
    }
}

/// Scans `text` (see the module documentation).
///
/// # Errors
/// A [`ScanError`] at the position of the first problem: size or depth limit, an unclosed
/// comment, tag or quoted value, or an end tag that does not match the open element.
pub fn scan(text: &str) -> Result<Scan, ScanError> {
    let start = Position { line: 1, column: 1 };
    if text.len() > MAX_URDF_BYTES {
        return Err(fail(
            start,
            format!(
                "the document is {} bytes, more than the {} MiB a URDF may have",
                text.len(),
                MAX_URDF_BYTES / (1024 * 1024)
            ),
        ));
    }
    let mut c = Cursor {
        bytes: text.as_bytes(),
        i: 0,
        line: 1,
        column: 1,
    };
    let mut out = Scan::default();
    let mut stack: Vec<(String, Position)> = Vec::new();
    while let Some(b) = c.peek() {
        if b != b'<' {
            c.bump();
            continue;
        }
        let at = c.pos();
        if c.skip_markup(at)? {
            continue;
        }
        if c.starts_with(b"</") {
            c.end_tag(at, &mut stack)?;
        } else {
            c.start_tag(at, &mut stack, &mut out)?;
        }
    }
    if let Some((open, at)) = stack.pop() {
        return Err(fail(at, format!("element <{open}> is never closed")));
    }
    Ok(out)
}

/// An attribute of a start tag: its name, its value and where its name begins.
type Attribute = (String, String, Position);

/// The value of the attribute `key` (empty when absent).
fn attribute(attrs: &[Attribute], key: &str) -> String {
    attrs
        .iter()
        .find(|(k, _, _)| k == key)
        .map(|(_, v, _)| v.clone())
        .unwrap_or_default()
}

impl Cursor<'_> {
    /// Skips a comment, CDATA section, processing instruction or declaration (`<!DOCTYPE`,
    /// past an internal subset in `[...]`) starting at the cursor; `Ok(false)` when none
    /// starts here, an error at `at` when it is not closed.
    fn skip_markup(&mut self, at: Position) -> Result<bool, ScanError> {
        if self.starts_with(b"<!--") {
            if !self.skip_past(b"-->") {
                return Err(fail(at, "comment is not closed (missing '-->')"));
            }
        } else if self.starts_with(b"<![CDATA[") {
            if !self.skip_past(b"]]>") {
                return Err(fail(at, "CDATA section is not closed (missing ']]>')"));
            }
        } else if self.starts_with(b"<?") {
            if !self.skip_past(b"?>") {
                return Err(fail(
                    at,
                    "processing instruction is not closed (missing '?>')",
                ));
            }
        } else if self.starts_with(b"<!") {
            let mut bracket = false;
            let mut closed = false;
            while let Some(b) = self.bump() {
                match b {
                    b'[' => bracket = true,
                    b']' => bracket = false,
                    b'>' if !bracket => {
                        closed = true;
                        break;
                    }
                    _ => {}
                }
            }
            if !closed {
                return Err(fail(at, "declaration is not closed (missing '>')"));
            }
        } else {
            return Ok(false);
        }
        Ok(true)
    }

    /// Reads an end tag `</name>` at the cursor and closes the open element it names; an
    /// error when it is not closed, closes another element or nothing is open.
    fn end_tag(
        &mut self,
        at: Position,
        stack: &mut Vec<(String, Position)>,
    ) -> Result<(), ScanError> {
        self.skip(2);
        let name = self.name();
        self.skip_ws();
        if self.peek() != Some(b'>') {
            return Err(fail(at, format!("end tag </{name}> is not closed")));
        }
        self.bump();
        match stack.pop() {
            Some((open, _)) if open == name => Ok(()),
            Some((open, open_at)) => Err(fail(
                at,
                format!(
                    "end tag </{name}> does not close <{open}> (opened at line {}, column {})",
                    open_at.line, open_at.column
                ),
            )),
            None => Err(fail(at, format!("end tag </{name}> without a start tag"))),
        }
    }

    /// Reads a start tag at the cursor: its attributes, the depth limit, the numbers of a
    /// `<link>` or `<joint>` element's children, what [`record_element`] records, and the
    /// element opened unless it closes itself.
    fn start_tag(
        &mut self,
        at: Position,
        stack: &mut Vec<(String, Position)>,
        out: &mut Scan,
    ) -> Result<(), ScanError> {
        self.bump();
        let name = self.name();
        if name.is_empty() {
            return Err(fail(at, "'<' not followed by an element name"));
        }
        let (attrs, self_closing) = self.attributes(at, &name)?;
        let depth = stack.len() + 1;
        if depth > MAX_XML_DEPTH {
            return Err(fail(
                at,
                format!("elements are nested more than {MAX_XML_DEPTH} levels deep"),
            ));
        }
        let in_robot_element = stack.first().is_some_and(|(n, _)| n == "robot")
            && stack
                .get(1)
                .is_some_and(|(n, _)| n == "link" || n == "joint");
        if in_robot_element {
            for (key, value, attr_at) in &attrs {
                check_number_attribute(&name, key, value, *attr_at)?;
            }
        }
        record_element(stack, &name, &attrs, at, out)?;
        if !self_closing {
            stack.push((name, at));
        }
        Ok(())
    }

    /// The attributes of the start tag `<name` up to its `>` or `/>`, and whether it closes
    /// itself; an error for an unclosed tag, an attribute without a value, an unquoted or
    /// unclosed value.
    fn attributes(
        &mut self,
        at: Position,
        name: &str,
    ) -> Result<(Vec<Attribute>, bool), ScanError> {
        let mut attrs: Vec<Attribute> = Vec::new();
        loop {
            self.skip_ws();
            match self.peek() {
                None => return Err(fail(at, format!("start tag <{name}> is not closed"))),
                Some(b'>') => {
                    self.bump();
                    return Ok((attrs, false));
                }
                Some(b'/') => {
                    self.bump();
                    if self.peek() != Some(b'>') {
                        return Err(fail(
                            self.pos(),
                            format!("expected '>' after '/' in <{name}>"),
                        ));
                    }
                    self.bump();
                    return Ok((attrs, true));
                }
                Some(_) => attrs.push(self.attribute(name)?),
            }
        }
    }

    /// One `key="value"` (or single-quoted) attribute of `<name>` at the cursor.
    fn attribute(&mut self, name: &str) -> Result<Attribute, ScanError> {
        let attr_at = self.pos();
        let key = self.name();
        if key.is_empty() {
            return Err(fail(attr_at, format!("unexpected character in <{name}>")));
        }
        self.skip_ws();
        if self.peek() != Some(b'=') {
            return Err(fail(
                attr_at,
                format!("attribute '{key}' of <{name}> has no value"),
            ));
        }
        self.bump();
        self.skip_ws();
        let quote = match self.peek() {
            Some(q @ (b'"' | b'\'')) => q,
            _ => {
                return Err(fail(
                    attr_at,
                    format!("attribute '{key}' of <{name}> is not quoted"),
                ));
            }
        };
        self.bump();
        let vstart = self.i;
        while self.peek().is_some_and(|b| b != quote) {
            self.bump();
        }
        if self.peek().is_none() {
            return Err(fail(
                attr_at,
                format!("value of attribute '{key}' of <{name}> is not closed"),
            ));
        }
        let value = String::from_utf8_lossy(&self.bytes[vstart..self.i]).into_owned();
        self.bump();
        Ok((key, value, attr_at))
    }
}

/// Records a `<link>` or `<joint>` directly under `<robot>` (a name defined twice and an
/// unknown joint type are errors) and a joint's `<limit>` child, for the element `name`
/// opened at `at` below the open elements `stack`.
fn record_element(
    stack: &[(String, Position)],
    name: &str,
    attrs: &[Attribute],
    at: Position,
    out: &mut Scan,
) -> Result<(), ScanError> {
    let depth = stack.len() + 1;
    let parent = stack.last().map(|(n, _)| n.as_str());
    match (depth, parent, name) {
        (2, Some("robot"), "link") => {
            let link_name = attribute(attrs, "name");
            if let Some(first) = out.links.iter().find(|l| l.name == link_name) {
                return Err(fail(
                    at,
                    format!(
                        "link '{link_name}' is defined twice (first at line {}, column {})",
                        first.at.line, first.at.column
                    ),
                ));
            }
            out.links.push(ScannedLink {
                name: link_name,
                at,
            });
        }
        (2, Some("robot"), "joint") => {
            let joint_name = attribute(attrs, "name");
            let kind = attribute(attrs, "type");
            const TYPES: [&str; 6] = [
                "revolute",
                "continuous",
                "prismatic",
                "fixed",
                "floating",
                "planar",
            ];
            if !TYPES.contains(&kind.as_str()) {
                return Err(fail(
                    at,
                    format!(
                        "joint '{joint_name}' has type '{kind}' (expected one of: {})",
                        TYPES.join(", ")
                    ),
                ));
            }
            if let Some(first) = out.joints.iter().find(|j| j.name == joint_name) {
                return Err(fail(
                    at,
                    format!(
                        "joint '{joint_name}' is defined twice (first at line {}, column {})",
                        first.at.line, first.at.column
                    ),
                ));
            }
            out.joints.push(ScannedJoint {
                name: joint_name,
                kind,
                at,
                has_limit: false,
            });
        }
        (3, Some("joint"), "limit") if stack.first().is_some_and(|(n, _)| n == "robot") => {
            if let Some(j) = out.joints.last_mut() {
                j.has_limit = true;
            }
        }
        _ => {}
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_links_joints_and_limits_with_positions() {
        let text = "<?xml version='1.0'?>\n<!-- a <joint> in a comment -->\n<robot name='r'>\n  <link name='a'/>\n  <link name=\"b\"></link>\n  <joint name='j' type='revolute'>\n    <limit lower='-1' upper='1'/>\n  </joint>\n  <joint name='k' type='continuous'></joint>\n  <transmission name='t'><joint name='j'/></transmission>\n</robot>\n";
        let s = scan(text).unwrap();
        assert_eq!(s.links.len(), 2);
        assert_eq!(s.link_at("b"), Some(Position { line: 5, column: 3 }));
        assert_eq!(s.joints.len(), 2);
        let j = s.joint("j").unwrap();
        assert_eq!(
            (j.kind.as_str(), j.has_limit, j.at.line),
            ("revolute", true, 6)
        );
        assert!(!s.joint("k").unwrap().has_limit);
    }

    #[test]
    fn bad_numbers_duplicates_and_joint_types_name_their_position() {
        let doc = |body: &str| format!("<robot name='r'>\n  <link name='a'/>\n{body}\n</robot>\n");
        let joint = |origin: &str| {
            doc(&format!(
                "  <link name='b'/>\n  <joint name='j' type='revolute'>\n    <parent link='a'/><child link='b'/>\n    <origin {origin}/>\n  </joint>"
            ))
        };
        let e = scan(&joint("xyz='0 0.1 x'")).unwrap_err();
        assert_eq!(
            e.at,
            Position {
                line: 6,
                column: 13
            }
        );
        assert!(e.message.contains("'x' is not a number"), "{}", e.message);
        let e = scan(&joint("rpy='0 0'")).unwrap_err();
        assert!(
            e.message.contains("holds 2 numbers, expected 3"),
            "{}",
            e.message
        );
        let e = scan(&joint("xyz='0 nan 0'")).unwrap_err();
        assert!(e.message.contains("not a finite number"), "{}", e.message);
        // Non-numeric attributes elsewhere are not checked.
        assert!(scan(&doc("  <gazebo><origin xyz='any text'/></gazebo>")).is_ok());
        let e = scan(&doc("  <link name='a'/>")).unwrap_err();
        assert_eq!(e.at, Position { line: 3, column: 3 });
        assert!(
            e.message
                .contains("link 'a' is defined twice (first at line 2, column 3)"),
            "{}",
            e.message
        );
        let e = scan(&doc("  <joint name='j' type='hinge'/>")).unwrap_err();
        assert!(e.message.contains("type 'hinge'"), "{}", e.message);
    }

    #[test]
    fn mismatched_and_unclosed_tags_name_their_position() {
        let e = scan("<robot>\n  <link name='a'>\n</robot>").unwrap_err();
        assert_eq!(e.at, Position { line: 3, column: 1 });
        assert!(
            e.message.contains("opened at line 2, column 3"),
            "{}",
            e.message
        );
        let e = scan("<robot>\n <link name='a>\n</robot>").unwrap_err();
        assert_eq!(e.at.line, 2);
        let e = scan("<robot>").unwrap_err();
        assert!(e.message.contains("never closed"));
        let e = scan("<robot><!-- x </robot>").unwrap_err();
        assert!(e.message.contains("comment"));
    }

    #[test]
    fn columns_count_characters() {
        let e = scan("<robot name='é'>\n  é <x></robot>").unwrap_err();
        assert_eq!(e.at, Position { line: 2, column: 8 });
    }

    #[test]
    fn depth_limit_is_exact() {
        let ok = "<a>".repeat(MAX_XML_DEPTH) + &"</a>".repeat(MAX_XML_DEPTH);
        assert!(scan(&ok).is_ok());
        let deep = "<a>".repeat(MAX_XML_DEPTH + 1) + &"</a>".repeat(MAX_XML_DEPTH + 1);
        let e = scan(&deep).unwrap_err();
        assert_eq!(e.at.column, 3 * MAX_XML_DEPTH + 1);
    }
}
