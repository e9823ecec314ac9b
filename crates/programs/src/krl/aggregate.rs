//! KRL aggregates `{[TYPE:] NAME value, ...}` and the targets, axis values and increments
//! read from them.

use robocal_kinematics::pose::{AngleUnit, PoseConvention, pose_from_vector};

use super::KRL_ENCODING;
use crate::error::{ProgramError, Result};
use crate::lex::Cursor;
use crate::model::{
    CartesianTarget, Configuration, Increment, IncrementFrame, JointTarget, NumberField, Span,
};

/// A value inside an aggregate.
#[derive(Debug, Clone)]
pub(super) enum Value {
    Num(NumberField),
    /// `'B010'`-style bit string: the number and the span of the whole literal.
    Bits(u32, Span),
    Other,
}

/// An aggregate `{[TYPE:] NAME value, ...}`: its type prefix (upper case) and components.
#[derive(Debug, Clone)]
pub(super) struct Aggregate {
    pub(super) kind: Option<String>,
    pub(super) items: Vec<(String, Value)>,
}

impl Aggregate {
    pub(super) fn num(&self, name: &str) -> Option<NumberField> {
        self.items.iter().find_map(|(n, v)| match v {
            Value::Num(f) if n == name => Some(*f),
            _ => None,
        })
    }

    pub(super) fn int(&self, name: &str) -> Option<(u32, Span)> {
        self.items.iter().find_map(|(n, v)| match v {
            Value::Num(f) if n == name && f.value >= 0.0 && f.value.fract() == 0.0 => {
                Some((f.value as u32, f.span))
            }
            Value::Bits(b, s) if n == name => Some((*b, *s)),
            _ => None,
        })
    }

    fn pose_fields(&self) -> Option<Vec<NumberField>> {
        ["X", "Y", "Z", "A", "B", "C"]
            .iter()
            .map(|n| self.num(n))
            .collect()
    }

    fn axis_fields(&self) -> Option<Vec<NumberField>> {
        let mut out = Vec::new();
        for i in 1..=12 {
            match self.num(&format!("A{i}")) {
                Some(f) => out.push(f),
                None => break,
            }
        }
        (out.len() >= 4).then_some(out)
    }
}

/// Parse an aggregate; the cursor is on `{`.
pub(super) fn aggregate(c: &mut Cursor, depth: usize) -> Result<Aggregate> {
    if depth > 8 {
        return Err(c.error("aggregates nested too deeply"));
    }
    let open = c.pos;
    c.expect(b'{', "'{'")?;
    let mut kind = None;
    let mut items = Vec::new();
    // Optional `TYPE:` prefix.
    let save = *c;
    if let Some(id) = c.ident() {
        if c.eat(b':') {
            kind = Some(id.to_ascii_uppercase());
        } else {
            *c = save;
        }
    }
    if c.eat(b'}') {
        return Ok(Aggregate { kind, items });
    }
    loop {
        c.skip_ws();
        let Some(name) = c.ident() else {
            if c.pos >= c.end {
                return Err(ProgramError::Syntax {
                    at: c.file.location(open),
                    reason: "unbalanced bracket '{' is never closed".into(),
                });
            }
            return Err(c.error("expected a component name"));
        };
        let name = name.to_ascii_uppercase();
        // Array components such as `POINT2[] " "`.
        if c.peek() == Some(b'[') {
            while c.peek().is_some_and(|b| b != b']') {
                c.pos += 1;
            }
            c.expect(b']', "']'")?;
        }
        c.skip_ws();
        let value = component_value(c, depth)?;
        items.push((name, value));
        if items.len() > 64 {
            return Err(c.error("aggregate has too many components"));
        }
        if c.eat(b'}') {
            return Ok(Aggregate { kind, items });
        }
        if !c.eat(b',') {
            if c.at_end() {
                return Err(ProgramError::Syntax {
                    at: c.file.location(open),
                    reason: "unbalanced bracket '{' is never closed".into(),
                });
            }
            return Err(c.error("expected ',' or '}'"));
        }
    }
}

/// The value of one aggregate component (the cursor on it): a number, a bit string
/// `'B010'`, or anything else (a nested aggregate, a string, an enum `#NAME`, a name) as
/// [`Value::Other`].
fn component_value(c: &mut Cursor, depth: usize) -> Result<Value> {
    Ok(match c.peek() {
        Some(b'{') => {
            aggregate(c, depth + 1)?;
            Value::Other
        }
        Some(b'\'') => {
            let s = c.pos;
            c.pos += 1;
            while c.peek().is_some_and(|b| b != b'\'') {
                c.pos += 1;
            }
            if c.peek() != Some(b'\'') {
                return Err(c.error("unterminated ' string"));
            }
            c.pos += 1;
            let lit = &c.file.bytes[s + 1..c.pos - 1];
            if lit.first().is_some_and(|b| *b == b'B' || *b == b'b')
                && lit.len() > 1
                && lit.len() <= 33
                && lit[1..].iter().all(|b| *b == b'0' || *b == b'1')
            {
                let bits = lit[1..]
                    .iter()
                    .fold(0u32, |a, b| (a << 1) | u32::from(*b == b'1'));
                Value::Bits(bits, c.file.span(c.index, s, c.pos))
            } else {
                Value::Other
            }
        }
        Some(b'"') => {
            c.pos += 1;
            while c.peek().is_some_and(|b| b != b'"') {
                c.pos += 1;
            }
            if !c.eat(b'"') {
                return Err(c.error("unterminated \" string"));
            }
            Value::Other
        }
        Some(b'#') => {
            c.ident();
            Value::Other
        }
        Some(b) if b.is_ascii_alphabetic() || b == b'$' => {
            c.ident();
            Value::Other
        }
        _ => Value::Num(c.number()?),
    })
}

/// The Cartesian target of an aggregate with `X, Y, Z, A, B, C` (mm, deg) and the
/// configuration `S`/`T` where stated; `None` when a pose component is missing.
pub(super) fn cartesian(
    agg: &Aggregate,
    name: Option<String>,
    file: usize,
    line: usize,
) -> Option<CartesianTarget> {
    let fields = agg.pose_fields()?;
    let v: Vec<f64> = fields.iter().map(|f| f.value).collect();
    let pose = pose_from_vector(
        PoseConvention::KukaAbc,
        &[
            v[0] / 1000.0,
            v[1] / 1000.0,
            v[2] / 1000.0,
            v[3].to_radians(),
            v[4].to_radians(),
            v[5].to_radians(),
        ],
    )
    .ok()?;
    let s = agg.int("S");
    let t = agg.int("T");
    let config = if s.is_some() || t.is_some() {
        Configuration::Kuka {
            s: s.map(|x| x.0),
            t: t.map(|x| x.0),
            s_span: s.map(|x| x.1),
            t_span: t.map(|x| x.1),
        }
    } else {
        Configuration::None
    };
    Some(CartesianTarget {
        pose,
        config,
        encoding: KRL_ENCODING,
        fields,
        name,
        decl_line: line,
        decl_file: file,
    })
}

/// The joint target of an axis aggregate `{A1 .., A2 .., ..}` (at least four axes, deg).
pub(super) fn axis(
    agg: &Aggregate,
    name: Option<String>,
    file: usize,
    line: usize,
) -> Option<JointTarget> {
    let fields = agg.axis_fields()?;
    Some(JointTarget {
        joints: fields.iter().map(|f| f.value.to_radians()).collect(),
        unit: AngleUnit::Deg,
        fields,
        name,
        decl_line: line,
        decl_file: file,
    })
}

/// The Cartesian increment of `LIN_REL`/`PTP_REL` (the cursor after the keyword): an aggregate
/// of constants `X`, `Y`, `Z` (mm) and `A`, `B`, `C` (deg), then optionally an approximation
/// keyword (`C_DIS`, `C_PTP`, ..) and `#BASE` (the default) or `#TOOL`. `None` for anything
/// else (axis increments, external axes, names, expressions).
pub(super) fn relative_increment(c: &mut Cursor) -> Result<Option<Increment>> {
    c.skip_ws();
    if c.peek() != Some(b'{') {
        return Ok(None);
    }
    let agg = aggregate(c, 0)?;
    if agg
        .kind
        .as_deref()
        .is_some_and(|k| k != "POS" && k != "E6POS" && k != "FRAME")
    {
        return Ok(None);
    }
    let mut rotates = false;
    for (name, value) in &agg.items {
        match (name.as_str(), value) {
            ("X" | "Y" | "Z", Value::Num(_)) => {}
            ("A" | "B" | "C", Value::Num(f)) => rotates |= f.value != 0.0,
            _ => return Ok(None),
        }
    }
    let mut frame = IncrementFrame::Frame;
    while let Some(word) = c.ident() {
        match word.to_ascii_uppercase().as_str() {
            "#TOOL" => frame = IncrementFrame::Tool,
            "#BASE" => frame = IncrementFrame::Frame,
            w if w.starts_with("C_") => {}
            _ => return Ok(None),
        }
    }
    if !c.at_end() {
        return Ok(None);
    }
    Ok(Some(Increment {
        frame,
        translation: [agg.num("X"), agg.num("Y"), agg.num("Z")],
        metres_per_unit: 1e-3,
        rotates,
    }))
}
