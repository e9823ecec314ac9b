//! The RAPID tokeniser and the cutting of a file into statements.

use super::*;

/// What a RAPID token is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum TokKind {
    Ident,
    Number,
    Str,
    /// `:=`
    Assign,
    /// Any other single character (brackets, comma, backslash, operators).
    Punct(u8),
}

/// One token: its kind, byte range in the source and 1-based line/column of its start.
#[derive(Debug, Clone, Copy)]
pub(super) struct Token {
    pub(super) kind: TokKind,
    pub(super) start: usize,
    pub(super) end: usize,
    pub(super) line: usize,
    pub(super) col: usize,
}

impl Token {
    pub(super) fn is_punct(&self, c: u8) -> bool {
        self.kind == TokKind::Punct(c)
    }
}

/// The RAPID tokeniser: comments (`!` to the end of the line), whitespace and the `%%%`
/// header block of .prg/.mod files are dropped. Numbers are unsigned here; a sign is a
/// separate `-`/`+` token. It yields one token at a time, so a file is read without holding
/// all of its tokens; [`Lexer::statement`] reads again the tokens of one statement found
/// before.
pub(super) struct Lexer<'a> {
    pub(super) src: &'a [u8],
    pub(super) file: &'a str,
    /// Next byte to read.
    pub(super) i: usize,
    /// Where reading stops (the end of the file, or of a statement read again).
    pub(super) end: usize,
    /// 1-based line of byte `i`.
    pub(super) line: usize,
    /// Byte offset where that line starts.
    pub(super) line_start: usize,
    pub(super) at_line_start: bool,
    pub(super) in_header: bool,
}

impl<'a> Lexer<'a> {
    /// A lexer over the whole file.
    pub(super) fn new(src: &'a [u8], file: &'a str) -> Lexer<'a> {
        Lexer {
            src,
            file,
            i: 0,
            end: src.len(),
            line: 1,
            line_start: 0,
            at_line_start: true,
            in_header: false,
        }
    }

    /// A lexer over the statement `stmt` of `file`: the same tokens, with the same lines and
    /// columns, as the whole-file lexer gave for it. Its first byte starts a token, so the
    /// whole-file lexer was outside a header there.
    pub(super) fn statement(file: &'a SourceFile, stmt: &Stmt) -> Lexer<'a> {
        let (line, col) = file.line_col(stmt.start);
        Lexer {
            src: &file.bytes,
            file: &file.name,
            i: stmt.start,
            end: stmt.end,
            line,
            line_start: stmt.start + 1 - col,
            at_line_start: false,
            in_header: false,
        }
    }

    /// The next token, `None` at the end.
    pub(super) fn next_token(&mut self) -> Result<Option<Token>> {
        let src = self.src;
        while self.i < self.end {
            let c = src[self.i];
            if c == b'\n' {
                self.i += 1;
                self.line += 1;
                self.line_start = self.i;
                self.at_line_start = true;
                continue;
            }
            if c == b' ' || c == b'\t' || c == b'\r' || c == 0x0c {
                self.i += 1;
                continue;
            }
            // `%%%` lines open and close the header block of .prg/.mod files; the VERSION
            // and LANGUAGE lines between them are not RAPID statements.
            if self.at_line_start && src[self.i..].starts_with(b"%%%") {
                self.in_header = !self.in_header;
                self.i = skip_to_eol(src, self.i);
                continue;
            }
            self.at_line_start = false;
            if self.in_header || c == b'!' {
                self.i = skip_to_eol(src, self.i);
                continue;
            }
            let start = self.i;
            let col = start - self.line_start + 1;
            let kind = self.token_kind(c, col)?;
            return Ok(Some(Token {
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
    pub(super) fn token_kind(&mut self, c: u8, col: usize) -> Result<TokKind> {
        let (src, start) = (self.src, self.i);
        let error = |reason: &str| parse_error(self.file, self.line, col, reason);
        let mut i = start;
        let kind = if c.is_ascii_alphabetic() || c == b'_' {
            while i < src.len() && (src[i].is_ascii_alphanumeric() || src[i] == b'_') {
                i += 1;
            }
            TokKind::Ident
        } else if c.is_ascii_digit()
            || (c == b'.' && src.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            i = scan_number(src, i).ok_or_else(|| error("malformed number"))?;
            // A letter, digit or point glued to a number (`12.5.3`, `1e`, `3x`) is a typo.
            if i < src.len() && (src[i].is_ascii_alphanumeric() || src[i] == b'_' || src[i] == b'.')
            {
                let end = skip_word(src, i);
                return Err(error(&format!(
                    "malformed number `{}`",
                    String::from_utf8_lossy(&src[start..end])
                )));
            }
            TokKind::Number
        } else if c == b'"' {
            i += 1;
            loop {
                match src.get(i) {
                    None | Some(b'\n') | Some(b'\r') => {
                        return Err(error("string not closed on its line"));
                    }
                    Some(b'"') if src.get(i + 1) == Some(&b'"') => i += 2,
                    Some(b'\\') if src.get(i + 1) == Some(&b'\\') => i += 2,
                    Some(b'"') => {
                        i += 1;
                        break;
                    }
                    Some(_) => i += 1,
                }
            }
            TokKind::Str
        } else if c == b':' && src.get(i + 1) == Some(&b'=') {
            i += 2;
            TokKind::Assign
        } else {
            i += 1;
            TokKind::Punct(c)
        };
        self.i = i;
        Ok(kind)
    }
}

pub(super) fn skip_to_eol(src: &[u8], mut i: usize) -> usize {
    while i < src.len() && src[i] != b'\n' {
        i += 1;
    }
    i
}

pub(super) fn skip_word(src: &[u8], mut i: usize) -> usize {
    while i < src.len() && (src[i].is_ascii_alphanumeric() || src[i] == b'_' || src[i] == b'.') {
        i += 1;
    }
    i
}

/// Scans an unsigned decimal literal `123`, `1.5`, `.5`, `2.`, `9E9`, `9E+09`, `1.5e-3`
/// starting at `i`; returns the end, or `None` when an exponent has no digits.
pub(super) fn scan_number(src: &[u8], mut i: usize) -> Option<usize> {
    while i < src.len() && src[i].is_ascii_digit() {
        i += 1;
    }
    if i < src.len() && src[i] == b'.' {
        i += 1;
        while i < src.len() && src[i].is_ascii_digit() {
            i += 1;
        }
    }
    if i < src.len() && (src[i] == b'e' || src[i] == b'E') {
        i += 1;
        if i < src.len() && (src[i] == b'+' || src[i] == b'-') {
            i += 1;
        }
        let digits_start = i;
        while i < src.len() && src[i].is_ascii_digit() {
            i += 1;
        }
        if i == digits_start {
            return None;
        }
    }
    Some(i)
}
// ---------------------------------------------------------------------------
// Statements
// ---------------------------------------------------------------------------

pub(super) fn ident_is(src: &[u8], t: &Token, word: &str) -> bool {
    t.kind == TokKind::Ident && src[t.start..t.end].eq_ignore_ascii_case(word.as_bytes())
}

pub(super) fn text<'a>(src: &'a [u8], t: &Token) -> &'a str {
    // Tokens other than strings are ASCII by construction; strings may hold any byte.
    std::str::from_utf8(&src[t.start..t.end]).unwrap_or("")
}

/// Where the statement that starts at `tokens[0]` ends (the index after its last token).
/// Routine heads (`PROC main()`), block keywords (`IF .. THEN`, `WHILE .. DO`, `ENDPROC`)
/// and labels are statements of their own; everything else ends with `;`. Brackets must
/// balance inside every statement. `tokens` runs to the end of the file, or far enough: an
/// end before the last token given does not depend on the tokens after them.
pub(super) fn statement_end(src: &[u8], tokens: &[Token], file: &str) -> Result<usize> {
    let n = tokens.len();
    let start = 0usize;
    let mut j = start;
    while j < n && (ident_is(src, &tokens[j], "LOCAL") || ident_is(src, &tokens[j], "TASK")) {
        j += 1;
    }
    let head = tokens.get(j).copied().unwrap_or(tokens[start]);
    let word = if head.kind == TokKind::Ident {
        text(src, &head).to_ascii_uppercase()
    } else {
        String::new()
    };
    let end = match word.as_str() {
        "MODULE" | "PROC" | "FUNC" | "TRAP" | "TEST" | "RECORD" => {
            let mut k = j + 1;
            while k < n && tokens[k].line == head.line {
                k += 1;
            }
            k
        }
        "ENDMODULE" | "ENDPROC" | "ENDFUNC" | "ENDTRAP" | "ENDIF" | "ENDWHILE" | "ENDFOR"
        | "ENDTEST" | "ENDRECORD" | "ELSE" | "UNDO" | "BACKWARD" => j + 1,
        "ERROR" => {
            // `ERROR (ERR_A, ERR_B)`: the list closes at the first `)` after its `(`.
            if tokens.get(j + 1).is_some_and(|t| t.is_punct(b'(')) {
                find_at_depth0(src, tokens, j + 2, file, |t| t.is_punct(b')'))? + 1
            } else {
                j + 1
            }
        }
        "DEFAULT" if tokens.get(j + 1).is_some_and(|t| t.is_punct(b':')) => j + 2,
        "IF" | "ELSEIF" => {
            find_at_depth0(src, tokens, j + 1, file, |t| {
                ident_is(src, t, "THEN") || t.is_punct(b';')
            })? + 1
        }
        "WHILE" | "FOR" => {
            find_at_depth0(src, tokens, j + 1, file, |t| ident_is(src, t, "DO"))? + 1
        }
        "CASE" => find_at_depth0(src, tokens, j + 1, file, |t| t.is_punct(b':'))? + 1,
        _ if head.kind == TokKind::Ident && j + 1 < n && tokens[j + 1].is_punct(b':') => j + 2,
        _ => find_at_depth0(src, tokens, j, file, |t| t.is_punct(b';'))? + 1,
    };
    check_brackets(src, &tokens[start..end], file)?;
    Ok(end)
}

/// A statement found by the first reading of a file: the byte range from its first token's
/// start to its last token's end, and whether it is a data declaration.
#[derive(Debug, Clone, Copy)]
pub(super) struct Stmt {
    pub(super) start: usize,
    pub(super) end: usize,
    pub(super) decl: bool,
}

/// Tokens lexed ahead at a time while a file is cut into statements.
pub(super) const LEX_AHEAD: usize = 4096;

/// Cuts `file` into statements, handing each one's tokens to `each` (the slice runs on
/// past the statement's `end`, as far as the tokens are lexed) as soon as its end is known,
/// so that at most a statement and [`LEX_AHEAD`] tokens are held. The errors are those of
/// lexing the whole file first and cutting it afterwards: a statement that does not end
/// before the tokens lexed so far is tried again with more, up to the end of the file.
pub(super) fn for_each_statement(
    file: &SourceFile,
    mut each: impl FnMut(&[Token], usize),
) -> Result<()> {
    let src = &file.bytes;
    let mut lexer = Lexer::new(src, &file.name);
    let mut buf: Vec<Token> = Vec::new();
    let mut pos = 0usize;
    let mut done = false;
    loop {
        let window = &buf[pos..];
        if !window.is_empty() {
            match statement_end(src, window, &file.name) {
                Ok(end) if end < window.len() || done => {
                    each(window, end);
                    pos += end;
                    continue;
                }
                Err(e) if done => return Err(e),
                _ => {}
            }
        } else if done {
            return Ok(());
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

/// Index of the first token at or after `from` (outside brackets) that satisfies `stop`;
/// an error naming the statement's first token when the file ends first.
pub(super) fn find_at_depth0(
    src: &[u8],
    tokens: &[Token],
    from: usize,
    file: &str,
    stop: impl Fn(&Token) -> bool,
) -> Result<usize> {
    let mut depth = 0i64;
    for (k, t) in tokens.iter().enumerate().skip(from) {
        if depth == 0 && stop(t) {
            return Ok(k);
        }
        match t.kind {
            TokKind::Punct(b'[' | b'(' | b'{') => depth += 1,
            TokKind::Punct(b']' | b')' | b'}') => depth -= 1,
            _ => {}
        }
        if depth < 0 {
            return Err(parse_error(
                file,
                t.line,
                t.col,
                &format!("unbalanced bracket: `{}` closes nothing", text(src, t)),
            ));
        }
        // A statement never runs into the next routine: that is a missing `;`.
        if k > from && depth == 0 && is_block_keyword(src, t) && !stop(t) {
            let first = tokens.get(from).unwrap_or(t);
            return Err(parse_error(
                file,
                first.line,
                first.col,
                &format!(
                    "statement is not closed by `;` before `{}` on line {}",
                    text(src, t),
                    t.line
                ),
            ));
        }
    }
    let t = tokens.get(from).or(tokens.last());
    let (line, col) = t.map(|t| (t.line, t.col)).unwrap_or((1, 1));
    if depth > 0 {
        return Err(parse_error(
            file,
            line,
            col,
            "unbalanced bracket: the file ends inside brackets",
        ));
    }
    Err(parse_error(
        file,
        line,
        col,
        "statement is not closed by `;` before the end of the file",
    ))
}

pub(super) fn is_block_keyword(src: &[u8], t: &Token) -> bool {
    const WORDS: [&str; 8] = [
        "ENDPROC",
        "ENDMODULE",
        "ENDFUNC",
        "ENDTRAP",
        "PROC",
        "MODULE",
        "FUNC",
        "TRAP",
    ];
    t.kind == TokKind::Ident && WORDS.iter().any(|w| ident_is(src, t, w))
}

/// Every `[`/`(`/`{` in a statement is closed by its partner in the same statement.
pub(super) fn check_brackets(src: &[u8], tokens: &[Token], file: &str) -> Result<()> {
    let mut stack: Vec<&Token> = Vec::new();
    for t in tokens {
        match t.kind {
            TokKind::Punct(b'[' | b'(' | b'{') => stack.push(t),
            TokKind::Punct(close @ (b']' | b')' | b'}')) => {
                let want = match close {
                    b']' => b'[',
                    b')' => b'(',
                    _ => b'{',
                };
                match stack.pop() {
                    Some(open) if open.is_punct(want) => {}
                    Some(open) => {
                        return Err(parse_error(
                            file,
                            t.line,
                            t.col,
                            &format!(
                                "unbalanced bracket: `{}` closes `{}` opened at line {}, column {}",
                                close as char,
                                text(src, open),
                                open.line,
                                open.col
                            ),
                        ));
                    }
                    None => {
                        return Err(parse_error(
                            file,
                            t.line,
                            t.col,
                            &format!("unbalanced bracket: `{}` closes nothing", close as char),
                        ));
                    }
                }
            }
            _ => {}
        }
    }
    if let Some(open) = stack.last() {
        return Err(parse_error(
            file,
            open.line,
            open.col,
            &format!("unbalanced bracket: `{}` is never closed", text(src, open)),
        ));
    }
    Ok(())
}

/// A syntax error at `file:line:col`.
pub(super) fn parse_error(file: &str, line: usize, col: usize, reason: &str) -> ProgramError {
    ProgramError::Syntax {
        at: Location {
            file: file.to_string(),
            line,
            column: col,
        },
        reason: reason.to_string(),
    }
}
