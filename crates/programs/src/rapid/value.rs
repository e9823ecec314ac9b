//! Aggregates (`[[x,y,z],[q1,q2,q3,q4],..]`) and the typed values read from them.

use super::*;

/// A number literal read from the file, sign included in its byte range.
#[derive(Debug, Clone, Copy)]
pub(super) struct NumLit {
    pub(super) value: f64,
    pub(super) start: usize,
    pub(super) end: usize,
    pub(super) line: usize,
    pub(super) col: usize,
}

/// Deepest nesting of `[` an aggregate may have (a robtarget has 3 levels).
pub const MAX_NESTING: usize = 32;

/// A parsed aggregate value.
#[derive(Debug, Clone)]
pub(super) enum Node {
    List {
        items: Vec<Node>,
        open: Token,
    },
    Num(NumLit),
    /// Anything else (a name, a string, `TRUE`, an expression): tokens `[from, to)`.
    Other {
        from: usize,
        to: usize,
    },
}

/// Parses one value starting at token `*pos` (not beyond `end`).
pub(super) fn parse_node(
    src: &[u8],
    tokens: &[Token],
    pos: &mut usize,
    end: usize,
    file: &str,
    depth: usize,
) -> Result<Node> {
    let Some(t) = tokens.get(*pos).filter(|_| *pos < end).copied() else {
        let last = tokens[end.saturating_sub(1).min(tokens.len() - 1)];
        return Err(parse_error(file, last.line, last.col, "value expected"));
    };
    if t.is_punct(b'[') {
        return parse_list(src, tokens, pos, end, file, depth, t);
    }
    if let Some(n) = number_literal(src, tokens, pos, file, t)? {
        return Ok(n);
    }
    Ok(expression(tokens, pos, end))
}

/// The list that opens with the `[` token `t` at `*pos` (see [`parse_node`]).
fn parse_list(
    src: &[u8],
    tokens: &[Token],
    pos: &mut usize,
    end: usize,
    file: &str,
    depth: usize,
    t: Token,
) -> Result<Node> {
    if depth >= MAX_NESTING {
        return Err(parse_error(
            file,
            t.line,
            t.col,
            &format!("aggregate nested deeper than {MAX_NESTING} levels"),
        ));
    }
    *pos += 1;
    let mut items = Vec::new();
    if tokens.get(*pos).is_some_and(|t| t.is_punct(b']')) {
        *pos += 1;
        return Ok(Node::List { items, open: t });
    }
    loop {
        items.push(parse_node(src, tokens, pos, end, file, depth + 1)?);
        match tokens.get(*pos).filter(|_| *pos < end) {
            Some(c) if c.is_punct(b',') => *pos += 1,
            Some(c) if c.is_punct(b']') => {
                *pos += 1;
                return Ok(Node::List { items, open: t });
            }
            Some(c) => {
                return Err(parse_error(
                    file,
                    c.line,
                    c.col,
                    &format!("`,` or `]` expected, found `{}`", text(src, c)),
                ));
            }
            None => {
                return Err(parse_error(
                    file,
                    t.line,
                    t.col,
                    "unbalanced bracket: `[` is never closed",
                ));
            }
        }
    }
}

/// A signed or unsigned number at `*pos` (its first token `t`) followed by `,`, `]` or `;`:
/// the literal; `None` for anything else (an expression).
fn number_literal(
    src: &[u8],
    tokens: &[Token],
    pos: &mut usize,
    file: &str,
    t: Token,
) -> Result<Option<Node>> {
    // A signed or unsigned number followed by `,` or `]` is a literal; anything else is an
    // expression kept as opaque tokens.
    let (num_tok, sign_tok) = if (t.is_punct(b'-') || t.is_punct(b'+'))
        && tokens
            .get(*pos + 1)
            .is_some_and(|n| n.kind == TokKind::Number)
    {
        (tokens[*pos + 1], Some(t))
    } else {
        (t, None)
    };
    let after = *pos + if sign_tok.is_some() { 2 } else { 1 };
    let is_literal = num_tok.kind == TokKind::Number
        && tokens
            .get(after)
            .is_none_or(|n| n.is_punct(b',') || n.is_punct(b']') || n.is_punct(b';'));
    if is_literal {
        let start = sign_tok.map_or(num_tok.start, |s| s.start);
        // Spaces between a sign and its digits would be lost in a rewrite; keep them inside
        // the span (the rewrite prints the new number in place of the whole span).
        let literal = std::str::from_utf8(&src[num_tok.start..num_tok.end]).unwrap_or("");
        let mut value: f64 = literal.parse().map_err(|_| {
            parse_error(
                file,
                num_tok.line,
                num_tok.col,
                &format!("malformed number `{literal}`"),
            )
        })?;
        if !value.is_finite() {
            return Err(parse_error(
                file,
                num_tok.line,
                num_tok.col,
                &format!("number `{literal}` is out of range"),
            ));
        }
        if sign_tok.is_some_and(|s| s.is_punct(b'-')) {
            value = -value;
        }
        *pos = after;
        let first = sign_tok.unwrap_or(num_tok);
        return Ok(Some(Node::Num(NumLit {
            value,
            start,
            end: num_tok.end,
            line: first.line,
            col: first.col,
        })));
    }
    Ok(None)
}

/// An expression from `*pos` to the next `,` or `]` outside brackets (not beyond `end`),
/// kept as opaque tokens.
fn expression(tokens: &[Token], pos: &mut usize, end: usize) -> Node {
    let from = *pos;
    let mut depth = 0i64;
    while *pos < end {
        let c = tokens[*pos];
        if depth == 0 && (c.is_punct(b',') || c.is_punct(b']')) {
            break;
        }
        match c.kind {
            TokKind::Punct(b'[' | b'(' | b'{') => depth += 1,
            TokKind::Punct(b']' | b')' | b'}') => depth -= 1,
            _ => {}
        }
        *pos += 1;
    }
    Node::Other { from, to: *pos }
}

/// Digits after the decimal point of a printed number, less its exponent (`9E+09` has 0,
/// `1.5e-3` has 4), at most 12.
pub(crate) fn printed_decimals(text: &[u8]) -> u16 {
    let (mantissa, exp) = match text.iter().position(|c| *c == b'e' || *c == b'E') {
        Some(p) => (
            &text[..p],
            std::str::from_utf8(&text[p + 1..])
                .ok()
                .and_then(|s| s.parse::<i32>().ok())
                .unwrap_or(0),
        ),
        None => (text, 0),
    };
    let decimals = mantissa
        .iter()
        .position(|c| *c == b'.')
        .map_or(0, |p| mantissa.len() - p - 1) as i32;
    (decimals - exp).clamp(0, 12) as u16
}

/// The numbers of a list node of `n` numbers; `Ok(None)` when one of them is an expression.
pub(super) fn numbers<'n>(
    ctx: &Ctx,
    node: &'n Node,
    n: usize,
    what: &dyn Fn() -> String,
) -> Result<Option<Vec<&'n NumLit>>> {
    let Node::List { items, open } = node else {
        return Ok(None);
    };
    if items.len() != n {
        return Err(ctx.error_at(
            open,
            &format!("{} has {} values, {n} expected", what(), items.len()),
        ));
    }
    let mut out = Vec::with_capacity(n);
    for item in items {
        match item {
            Node::Num(v) => out.push(v),
            Node::Other { .. } => return Ok(None),
            Node::List { open, .. } => {
                return Err(ctx.error_at(open, &format!("{} holds numbers, not a list", what())));
            }
        }
    }
    Ok(Some(out))
}

/// The items of a list node that must have `n` of them.
pub(super) fn parts<'n>(
    ctx: &Ctx,
    node: &'n Node,
    n: usize,
    what: &dyn Fn() -> String,
) -> Result<Option<&'n [Node]>> {
    match node {
        Node::List { items, open } => {
            if items.len() != n {
                Err(ctx.error_at(
                    open,
                    &format!("{} has {} parts, {n} expected", what(), items.len()),
                ))
            } else {
                Ok(Some(items))
            }
        }
        _ => Ok(None),
    }
}

/// A `pose` `[[x,y,z],[q1,q2,q3,q4]]` node: the pose (metres) and its seven fields.
pub(super) fn pose_node(
    ctx: &Ctx,
    trans: &Node,
    rot: &Node,
    what: &dyn Fn() -> String,
) -> Result<Option<(Isometry3<f64>, Vec<NumberField>)>> {
    let Some(p) = numbers(ctx, trans, 3, &|| format!("the position of {}", what()))? else {
        return Ok(None);
    };
    let Some(q) = numbers(ctx, rot, 4, &|| format!("the quaternion of {}", what()))? else {
        return Ok(None);
    };
    let quat = Quaternion::new(q[0].value, q[1].value, q[2].value, q[3].value);
    if quat.norm().is_nan() || quat.norm() <= 1e-9 {
        let first = q[0];
        return Err(parse_error(
            &ctx.file.name,
            first.line,
            first.col,
            &format!("the quaternion of {} is zero", what()),
        ));
    }
    let pose = Isometry3::from_parts(
        Translation3::from(Vector3::new(p[0].value, p[1].value, p[2].value) * 1e-3),
        UnitQuaternion::from_quaternion(quat),
    );
    let fields = p.iter().chain(q.iter()).map(|n| ctx.field(n)).collect();
    Ok(Some((pose, fields)))
}

/// A `robtarget` value.
pub(super) fn robtarget(
    ctx: &Ctx,
    node: &Node,
    name: Option<&str>,
    line: usize,
) -> Result<Option<CartesianTarget>> {
    // The names of the parts are formatted only for an error message.
    let what = || match name {
        Some(n) => format!("robtarget {n}"),
        None => "the robtarget".to_string(),
    };
    let Some(items) = parts(ctx, node, 4, &|| {
        format!(
            "{} [[x,y,z],[q1,q2,q3,q4],[cf1,cf4,cf6,cfx],[eax_a,..]]",
            what()
        )
    })?
    else {
        return Ok(None);
    };
    let Some((pose, fields)) = pose_node(ctx, &items[0], &items[1], &what)? else {
        return Ok(None);
    };
    let Some(cf) = numbers(ctx, &items[2], 4, &|| format!("the confdata of {}", what()))? else {
        return Ok(None);
    };
    let mut values = [0i32; 4];
    let mut spans = [Span::new(0, 0, (0, 0), (0, 0)); 4];
    for (k, c) in cf.iter().enumerate() {
        if c.value.fract() != 0.0 || c.value.abs() > 1e6 {
            return Err(parse_error(
                &ctx.file.name,
                c.line,
                c.col,
                &format!(
                    "confdata of {}: cf values are whole quarter turns, not {}",
                    what(),
                    c.value
                ),
            ));
        }
        values[k] = c.value as i32;
        spans[k] = ctx.file.span(ctx.index, c.start, c.end);
    }
    Ok(Some(CartesianTarget {
        pose,
        config: Configuration::Abb { cf: values, spans },
        encoding: RAPID_ENCODING,
        fields,
        name: name.map(str::to_string),
        decl_line: line,
        decl_file: ctx.index,
    }))
}

/// A `jointtarget` value: the robot axes up to the first unused (`9E9`) one, degrees.
pub(super) fn jointtarget(
    ctx: &Ctx,
    node: &Node,
    name: Option<&str>,
    line: usize,
) -> Result<Option<JointTarget>> {
    // The names of the parts are formatted only for an error message.
    let what = || match name {
        Some(n) => format!("jointtarget {n}"),
        None => "the jointtarget".to_string(),
    };
    let Some(items) = parts(ctx, node, 2, &|| {
        format!("{} [[rax_1,..,rax_6],[eax_a,..,eax_f]]", what())
    })?
    else {
        return Ok(None);
    };
    let Some(axes) = numbers(ctx, &items[0], 6, &|| {
        format!("the robot axes of {}", what())
    })?
    else {
        return Ok(None);
    };
    let used: Vec<&NumLit> = axes
        .into_iter()
        .take_while(|a| a.value.abs() < 8.9e9)
        .collect();
    Ok(Some(JointTarget {
        joints: used.iter().map(|a| a.value.to_radians()).collect(),
        unit: AngleUnit::Deg,
        fields: used.iter().map(|a| ctx.field(a)).collect(),
        name: name.map(str::to_string),
        decl_line: line,
        decl_file: ctx.index,
    }))
}

/// Whether a pose node reads as the identity `[[0,0,0],[1,0,0,0]]`.
pub(super) fn is_identity(pose: &Isometry3<f64>) -> bool {
    pose.translation.vector.norm() < 1e-12 && pose.rotation.angle() < 1e-12
}

/// `TRUE`/`FALSE` of an `Other` node.
pub(super) fn bool_node(ctx: &Ctx, node: &Node) -> Option<bool> {
    let Node::Other { from, to } = node else {
        return None;
    };
    if to - from != 1 {
        return None;
    }
    let t = ctx.tok_text(&ctx.tokens[*from]).to_ascii_uppercase();
    match t.as_str() {
        "TRUE" => Some(true),
        "FALSE" => Some(false),
        _ => None,
    }
}

/// The string of an `Other` node that is one string literal (quotes removed).
pub(super) fn string_node(ctx: &Ctx, node: &Node) -> Option<String> {
    let Node::Other { from, to } = node else {
        return None;
    };
    let t = &ctx.tokens[*from];
    (to - from == 1 && t.kind == TokKind::Str).then(|| {
        let s = ctx.tok_text(t);
        s.get(1..s.len().saturating_sub(1))
            .unwrap_or("")
            .to_string()
    })
}
