//! The `/POS` section: its tokens and the taught positions.

use super::*;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum PosKind {
    Ident,
    /// A number, its sign included.
    Number,
    /// `'N U T, 0, 0, 0'` (quotes included in the range).
    Quoted,
    /// `********`: a component that is not taught.
    Untaught,
    Punct(u8),
}

#[derive(Debug, Clone, Copy)]
pub(super) struct PosTok {
    pub(super) kind: PosKind,
    pub(super) start: usize,
    pub(super) end: usize,
    pub(super) line: usize,
    pub(super) col: usize,
}

/// The tokeniser of `src[from..to]` (the body of the `/POS` section), one token at a time.
pub(super) struct PosLexer<'a> {
    pub(super) src: &'a [u8],
    pub(super) file: &'a str,
    /// Next byte to read.
    pub(super) i: usize,
    pub(super) to: usize,
    /// 1-based line of byte `i` and the byte offset where that line starts.
    pub(super) line: usize,
    pub(super) line_start: usize,
}

impl<'a> PosLexer<'a> {
    /// A lexer over `src[from..to]`; `line`/`line_start` are the 1-based line and byte offset
    /// of the line that contains `from`.
    pub(super) fn new(
        src: &'a [u8],
        from: usize,
        to: usize,
        line: usize,
        line_start: usize,
        file: &'a str,
    ) -> PosLexer<'a> {
        PosLexer {
            src,
            file,
            i: from,
            to,
            line,
            line_start,
        }
    }

    /// The next token, `None` at the end of the section.
    fn next_token(&mut self) -> Result<Option<PosTok>> {
        while self.i < self.to {
            let c = self.src[self.i];
            if c == b'\n' {
                self.i += 1;
                self.line += 1;
                self.line_start = self.i;
                continue;
            }
            if c.is_ascii_whitespace() {
                self.i += 1;
                continue;
            }
            let col = self.i - self.line_start + 1;
            let start = self.i;
            let kind = self.token_kind(c, col)?;
            return Ok(Some(PosTok {
                kind,
                start,
                end: self.i,
                line: self.line,
                col,
            }));
        }
        Ok(None)
    }

    /// Reads the token that starts with byte `c` at `i` (column `col`), leaving `i` after it.
    fn token_kind(&mut self, c: u8, col: usize) -> Result<PosKind> {
        let (src, to, start) = (self.src, self.to, self.i);
        let error = |reason: &str| parse_error(self.file, self.line, col, reason);
        let mut i = start;
        let kind = if c.is_ascii_alphabetic() || c == b'_' || c == b'$' {
            while i < to && (src[i].is_ascii_alphanumeric() || src[i] == b'_' || src[i] == b'$') {
                i += 1;
            }
            PosKind::Ident
        } else if c.is_ascii_digit()
            || ((c == b'-' || c == b'+' || c == b'.')
                && src
                    .get(i + 1)
                    .is_some_and(|d| d.is_ascii_digit() || *d == b'.'))
        {
            if c == b'-' || c == b'+' {
                i += 1;
            }
            let end = scan_decimal(src, i, to);
            let glued = end < to
                && (src[end].is_ascii_alphanumeric() || src[end] == b'.' || src[end] == b'_');
            if end == i || glued {
                let mut bad_end = end;
                while bad_end < to
                    && (src[bad_end].is_ascii_alphanumeric()
                        || src[bad_end] == b'.'
                        || src[bad_end] == b'_')
                {
                    bad_end += 1;
                }
                return Err(error(&format!(
                    "malformed number `{}`",
                    String::from_utf8_lossy(&src[start..bad_end])
                )));
            }
            i = end;
            PosKind::Number
        } else if c == b'\'' || c == b'"' {
            i += 1;
            while i < to && src[i] != c && src[i] != b'\n' {
                i += 1;
            }
            if i >= to || src[i] != c {
                return Err(error("quoted text not closed on its line"));
            }
            i += 1;
            PosKind::Quoted
        } else if c == b'*' {
            // Untaught components print as `********`.
            while i < to && src[i] == b'*' {
                i += 1;
            }
            PosKind::Untaught
        } else {
            i += 1;
            PosKind::Punct(c)
        };
        self.i = i;
        Ok(kind)
    }
}

/// End of the unsigned decimal `12`, `12.5`, `.5`, `1.0e-3` starting at `i`.
pub(super) fn scan_decimal(src: &[u8], mut i: usize, to: usize) -> usize {
    let digits = |src: &[u8], mut i: usize| {
        while i < to && src[i].is_ascii_digit() {
            i += 1;
        }
        i
    };
    i = digits(src, i);
    if i < to && src[i] == b'.' {
        i = digits(src, i + 1);
    }
    if i < to && (src[i] == b'e' || src[i] == b'E') {
        let mut k = i + 1;
        if k < to && (src[k] == b'+' || src[k] == b'-') {
            k += 1;
        }
        let e = digits(src, k);
        if e > k {
            i = e;
        }
    }
    i
}

/// One taught position (group 1).
#[derive(Debug, Clone)]
pub(super) struct PosEntry {
    pub(super) target: Target,
    pub(super) uf: Option<u32>,
    pub(super) ut: Option<u32>,
    /// The components printed as `*` (not taught): the position has no value.
    pub(super) untaught: Vec<String>,
}

pub(super) fn small_int(file: &SourceFile, t: &PosTok, what: &str) -> Result<u32> {
    let s = std::str::from_utf8(&file.bytes[t.start..t.end]).unwrap_or("");
    s.parse::<u32>().map_err(|_| {
        parse_error(
            &file.name,
            t.line,
            t.col,
            &format!("{what} must be a whole number, found `{s}`"),
        )
    })
}

/// Tokens lexed ahead at a time while the `/POS` section is read.
pub(super) const LEX_AHEAD: usize = 4096;

/// Parses the `/POS` section into entries by position number; lines with a second motion
/// group are returned for the not-understood list. The tokens are lexed as the entries are
/// read, so that at most an entry and [`LEX_AHEAD`] tokens are held; the errors are those of
/// lexing the whole section first and reading it afterwards (an entry that does not end
/// before the tokens lexed so far is read again with more, up to the end of the section).
pub(super) fn parse_positions(
    file: &SourceFile,
    index: usize,
    mut lexer: PosLexer<'_>,
) -> Result<(HashMap<u32, PosEntry>, Vec<usize>)> {
    let mut out = HashMap::new();
    let mut multi_group = Vec::new();
    let mut buf: Vec<PosTok> = Vec::new();
    let mut pos = 0usize;
    let mut done = false;
    loop {
        let window = &buf[pos..];
        if !window.is_empty() {
            match parse_position(file, index, window, &out) {
                Ok(p) if p.next < window.len() || done => {
                    if let Some(line) = p.multi_group_line
                        && !multi_group.contains(&line)
                    {
                        multi_group.push(line);
                    }
                    out.insert(p.number, p.entry);
                    pos += p.next;
                    continue;
                }
                Err(e) if done => return Err(e),
                _ => {}
            }
        } else if done {
            return Ok((out, multi_group));
        }
        buf.drain(..pos);
        pos = 0;
        let want = buf.len() + LEX_AHEAD.max(buf.len());
        while buf.len() < want {
            match lexer.next_token()? {
                Some(t) => buf.push(t),
                None => {
                    done = true;
                    break;
                }
            }
        }
    }
}

/// One `/POS` entry read by [`parse_position`].
pub(super) struct ParsedPos {
    /// Its position number `n` of `P[n]`.
    pub(super) number: u32,
    pub(super) entry: PosEntry,
    /// Index of the token after its `;`.
    pub(super) next: usize,
    /// Its line, when it has a motion group other than group 1.
    pub(super) multi_group_line: Option<usize>,
}

/// Reads the `/POS` entry `P[n]{ .. };` that starts at `toks[0]`; `known` holds the entries
/// read before it.
pub(super) fn parse_position(
    file: &SourceFile,
    index: usize,
    toks: &[PosTok],
    known: &HashMap<u32, PosEntry>,
) -> Result<ParsedPos> {
    let r = EntryReader { file, index, toks };
    let head = toks[0];
    let (n, k) = r.head()?;
    let (mut fields, k) = r.fields(k)?;
    let semi = r
        .get(k)
        .ok_or_else(|| r.end_err("expected `;` after the position"))?;
    if semi.kind != PosKind::Punct(b';') {
        return Err(r.err(&semi, "expected `;` after `}`"));
    }
    let name = format!("P[{n}]");
    let target = r.target(&name, head, &mut fields)?;
    if known.contains_key(&n) {
        return Err(parse_error(
            &file.name,
            head.line,
            head.col,
            &format!("{name} is defined twice in /POS"),
        ));
    }
    Ok(ParsedPos {
        number: n,
        entry: PosEntry {
            target,
            uf: fields.uf,
            ut: fields.ut,
            untaught: fields.untaught,
        },
        next: k + 1,
        multi_group_line: fields.multi_group.then_some(head.line),
    })
}

/// The tokens of a `/POS` entry (and what follows it, as far as lexed) with their file.
pub(super) struct EntryReader<'a> {
    pub(super) file: &'a SourceFile,
    pub(super) index: usize,
    pub(super) toks: &'a [PosTok],
}

/// What the fields of an entry say for motion group 1 (see [`EntryReader::fields`]).
#[derive(Default)]
pub(super) struct EntryFields {
    pub(super) uf: Option<u32>,
    pub(super) ut: Option<u32>,
    pub(super) config: Option<PosTok>,
    /// X, Y, Z, W, P, R.
    pub(super) cart: [Option<PosTok>; 6],
    /// Robot axes by number.
    pub(super) joints: Vec<(u32, PosTok)>,
    /// The components printed as `*`.
    pub(super) untaught: Vec<String>,
    /// The entry prints a motion group other than group 1.
    pub(super) multi_group: bool,
}

impl<'a> EntryReader<'a> {
    /// Token `k`, if lexed.
    fn get(&self, k: usize) -> Option<PosTok> {
        self.toks.get(k).copied()
    }

    /// The text of a token.
    fn tx(&self, t: &PosTok) -> &'a str {
        std::str::from_utf8(&self.file.bytes[t.start..t.end]).unwrap_or("")
    }

    /// "`what`, found `token`" at a token.
    fn err(&self, t: &PosTok, what: &str) -> ProgramError {
        parse_error(
            &self.file.name,
            t.line,
            t.col,
            &format!(
                "{what}, found `{}`",
                String::from_utf8_lossy(&self.file.bytes[t.start..t.end])
            ),
        )
    }

    /// "`what`: the /POS section ends first", at the section's last token.
    fn end_err(&self, what: &str) -> ProgramError {
        let (line, col) = self.toks.last().map_or((1, 1), |t| (t.line, t.col));
        parse_error(
            &self.file.name,
            line,
            col,
            &format!("{what}: the /POS section ends first"),
        )
    }

    /// `P[n]{` or `P[n:comment]{` at the start: the position number and the index after `{`.
    fn head(&self) -> Result<(u32, usize)> {
        let head = self.toks[0];
        if !(head.kind == PosKind::Ident && self.tx(&head) == "P") {
            return Err(self.err(&head, "expected a position `P[n]{`"));
        }
        let open = self.get(1).ok_or_else(|| self.end_err("expected `[`"))?;
        if !(open.kind == PosKind::Punct(b'[')) {
            return Err(self.err(&open, "expected `[` after P"));
        }
        let num = self
            .get(2)
            .ok_or_else(|| self.end_err("expected the position number"))?;
        if num.kind != PosKind::Number {
            return Err(self.err(&num, "expected the position number"));
        }
        let n = small_int(self.file, &num, "a position number")?;
        // Skip the optional `:"comment"` up to `]`, then `{`.
        let mut k = 3;
        let mut depth = 1;
        while let Some(t) = self.get(k) {
            k += 1;
            match t.kind {
                PosKind::Punct(b'[') => depth += 1,
                PosKind::Punct(b']') => {
                    depth -= 1;
                    if depth == 0 {
                        break;
                    }
                }
                PosKind::Punct(b'{' | b'}' | b';') => {
                    return Err(self.err(&t, "unbalanced bracket: `[` of P[] is not closed"));
                }
                _ => {}
            }
        }
        if depth != 0 {
            return Err(self.end_err("unbalanced bracket: `[` of P[] is not closed"));
        }
        let brace = self.get(k).ok_or_else(|| self.end_err("expected `{`"))?;
        if brace.kind != PosKind::Punct(b'{') {
            return Err(self.err(&brace, "expected `{` after P[..]"));
        }
        Ok((n, k + 1))
    }

    /// The groups and fields from token `k` to the entry's `}`: what they say and the index
    /// after the `}`.
    fn fields(&self, mut k: usize) -> Result<(EntryFields, usize)> {
        let mut f = EntryFields::default();
        let mut group = 0u32;
        loop {
            let t = self.get(k).ok_or_else(|| {
                self.end_err("unbalanced bracket: `{` of the position is not closed")
            })?;
            match t.kind {
                PosKind::Punct(b'}') => return Ok((f, k + 1)),
                PosKind::Punct(b',') => {
                    k += 1;
                    continue;
                }
                PosKind::Ident => {}
                _ => return Err(self.err(&t, "expected a field name")),
            }
            let key = self.tx(&t).to_string();
            let sep = self
                .get(k + 1)
                .ok_or_else(|| self.end_err("expected `:` or `=`"))?;
            if !matches!(sep.kind, PosKind::Punct(b':' | b'=')) {
                return Err(self.err(&sep, &format!("expected `:` or `=` after {key}")));
            }
            if key.len() >= 3
                && key.starts_with("GP")
                && key[2..].bytes().all(|b| b.is_ascii_digit())
            {
                group = key[2..].parse().unwrap_or(0);
                if group != 1 {
                    f.multi_group = true;
                }
                k += 2;
                continue;
            }
            let value = self
                .get(k + 2)
                .ok_or_else(|| self.end_err(&format!("expected the value of {key}")))?;
            k += 3;
            // An optional unit word after the value.
            if let Some(u) = self.get(k)
                && u.kind == PosKind::Ident
                && self
                    .get(k + 1)
                    .is_none_or(|x| !matches!(x.kind, PosKind::Punct(b':' | b'=')))
            {
                k += 1;
            }
            if group == 1 {
                self.field(&key, value, &mut f)?;
            }
        }
    }

    /// Records the field `key` of motion group 1 with its value token.
    fn field(&self, key: &str, value: PosTok, f: &mut EntryFields) -> Result<()> {
        let axis = |letter: char| {
            key.len() >= 2
                && key.starts_with(letter)
                && key[1..].bytes().all(|b| b.is_ascii_digit())
        };
        let untaught = value.kind == PosKind::Untaught;
        match key {
            "UF" => f.uf = Some(small_int(self.file, &value, "UF")?),
            "UT" => f.ut = Some(small_int(self.file, &value, "UT")?),
            "CONFIG" => {
                if value.kind != PosKind::Quoted {
                    return Err(self.err(&value, "CONFIG is a quoted string like 'N U T, 0, 0, 0'"));
                }
                f.config = Some(value);
            }
            "X" | "Y" | "Z" | "W" | "P" | "R" if untaught => f.untaught.push(key.to_string()),
            // An untaught robot axis makes the position untaught; an external axis is kept.
            _ if untaught && axis('J') => f.untaught.push(key.to_string()),
            _ if untaught && axis('E') => {}
            "X" | "Y" | "Z" | "W" | "P" | "R" => {
                if value.kind != PosKind::Number {
                    return Err(self.err(&value, &format!("malformed number for {key}")));
                }
                let slot = "XYZWPR".find(key).unwrap_or(0);
                f.cart[slot] = Some(value);
            }
            _ if axis('J') || axis('E') => {
                if value.kind != PosKind::Number {
                    return Err(self.err(&value, &format!("malformed number for {key}")));
                }
                if let Some(axis) = key.strip_prefix('J') {
                    f.joints.push((axis.parse().unwrap_or(0), value));
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// A printed number (its sign included) as a field.
    fn number(&self, t: &PosTok) -> Result<NumberField> {
        let text = &self.file.bytes[t.start..t.end];
        let s = std::str::from_utf8(text).unwrap_or("");
        let error = |reason: String| parse_error(&self.file.name, t.line, t.col, &reason);
        let value: f64 = s
            .parse()
            .map_err(|_| error(format!("malformed number `{s}`")))?;
        if !value.is_finite() {
            return Err(error(format!("number `{s}` is out of range")));
        }
        Ok(NumberField {
            span: self.file.span(self.index, t.start, t.end),
            value,
            decimals: printed_decimals(text.strip_prefix(b"-").unwrap_or(text)),
        })
    }

    /// The target of entry `name` (its first token `head`) from its fields.
    fn target(&self, name: &str, head: PosTok, f: &mut EntryFields) -> Result<Target> {
        if !f.untaught.is_empty() {
            // Not taught: the robot has nowhere to go until it is; nothing to correct.
            return Ok(Target::Unknown(name.to_string()));
        }
        if f.cart.iter().any(Option::is_some) {
            if !f.joints.is_empty() {
                return Err(parse_error(
                    &self.file.name,
                    head.line,
                    head.col,
                    &format!("{name} has both X..R and J values"),
                ));
            }
            return self.cartesian(name, head, f);
        }
        if f.joints.is_empty() {
            return Ok(Target::Unknown(name.to_string()));
        }
        f.joints.sort_by_key(|(j, _)| *j);
        let fields = f
            .joints
            .iter()
            .map(|(_, t)| self.number(t))
            .collect::<Result<Vec<_>>>()?;
        Ok(Target::Joints(Box::new(JointTarget {
            joints: fields.iter().map(|f| f.value.to_radians()).collect(),
            unit: AngleUnit::Deg,
            fields,
            name: Some(name.to_string()),
            decl_line: head.line,
            decl_file: self.index,
        })))
    }

    /// The Cartesian target of entry `name` from its X..R fields and configuration.
    fn cartesian(&self, name: &str, head: PosTok, f: &EntryFields) -> Result<Target> {
        let mut fields = Vec::with_capacity(6);
        for (slot, t) in f.cart.iter().enumerate() {
            let t = t.ok_or_else(|| {
                parse_error(
                    &self.file.name,
                    head.line,
                    head.col,
                    &format!("{name} has no {}", &"XYZWPR"[slot..=slot]),
                )
            })?;
            fields.push(self.number(&t)?);
        }
        let v: Vec<f64> = fields.iter().map(|f| f.value).collect();
        // `matrix_from_rpy` is orthonormal by construction; the direct (non-iterative)
        // conversion keeps it exact.
        let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            matrix_from_rpy([v[3].to_radians(), v[4].to_radians(), v[5].to_radians()]),
        ));
        let pose = Isometry3::from_parts(
            Translation3::from(Vector3::new(v[0], v[1], v[2]) * 1e-3),
            rotation,
        );
        let config = match f.config {
            Some(c) => Configuration::Fanuc {
                text: String::from_utf8_lossy(&self.file.bytes[c.start + 1..c.end - 1])
                    .into_owned(),
                span: self.file.span(self.index, c.start + 1, c.end - 1),
            },
            None => Configuration::None,
        };
        Ok(Target::Cartesian(Box::new(CartesianTarget {
            pose,
            config,
            encoding: FANUC_ENCODING,
            fields,
            name: Some(name.to_string()),
            decl_line: head.line,
            decl_file: self.index,
        })))
    }
}
