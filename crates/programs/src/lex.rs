//! Byte-level scanning shared by the dialects: numbers with their span and printed
//! precision, identifiers, whitespace.
//!
//! Files are scanned as bytes so that any encoding of comments (UTF-8, Latin-1) passes
//! through untouched; the syntax that matters (numbers, names, brackets) is ASCII.

use crate::error::{ProgramError, Result};
use crate::model::{NumberField, SourceFile};

/// A cursor over one file's bytes.
#[derive(Debug, Clone, Copy)]
pub struct Cursor<'a> {
    /// The file.
    pub file: &'a SourceFile,
    /// Its index in the program.
    pub index: usize,
    /// Current byte offset.
    pub pos: usize,
    /// Offset where scanning stops (end of the line or statement).
    pub end: usize,
    /// For a statement over several lines: the byte that starts a comment running to the
    /// end of its line. Line breaks and such comments then count as whitespace.
    pub comment: Option<u8>,
}

impl<'a> Cursor<'a> {
    /// A cursor over `start..end` of `file`.
    pub fn new(file: &'a SourceFile, index: usize, start: usize, end: usize) -> Cursor<'a> {
        Cursor {
            file,
            index,
            pos: start,
            end,
            comment: None,
        }
    }

    /// A cursor over a statement `start..end` that may span several lines: line breaks and
    /// comments opened by `comment` (to the end of their line) count as whitespace.
    pub fn multiline(
        file: &'a SourceFile,
        index: usize,
        start: usize,
        end: usize,
        comment: u8,
    ) -> Cursor<'a> {
        Cursor {
            comment: Some(comment),
            ..Cursor::new(file, index, start, end)
        }
    }

    /// The next byte, if any.
    pub fn peek(&self) -> Option<u8> {
        (self.pos < self.end).then(|| self.file.bytes[self.pos])
    }

    /// Skip spaces and tabs (and, in a [`Cursor::multiline`] statement, line breaks and
    /// comments).
    pub fn skip_ws(&mut self) {
        loop {
            match self.peek() {
                Some(b' ' | b'\t') => self.pos += 1,
                Some(b'\r' | b'\n') if self.comment.is_some() => self.pos += 1,
                Some(c) if Some(c) == self.comment => {
                    while !matches!(self.peek(), None | Some(b'\n')) {
                        self.pos += 1;
                    }
                }
                _ => return,
            }
        }
    }

    /// Whether only whitespace is left.
    pub fn at_end(&mut self) -> bool {
        self.skip_ws();
        self.pos >= self.end
    }

    /// Consume `b` (after whitespace) if it is next.
    pub fn eat(&mut self, b: u8) -> bool {
        self.skip_ws();
        if self.peek() == Some(b) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    /// A syntax error at the current position.
    pub fn error(&self, reason: impl Into<String>) -> ProgramError {
        ProgramError::Syntax {
            at: self.file.location(self.pos.min(self.file.bytes.len())),
            reason: reason.into(),
        }
    }

    /// Consume `b` or fail with "expected `what`".
    pub fn expect(&mut self, b: u8, what: &str) -> Result<()> {
        if self.eat(b) {
            Ok(())
        } else {
            Err(self.error(format!("expected {what}")))
        }
    }

    /// An identifier (`[A-Za-z_$#][A-Za-z0-9_.$]*`), after whitespace.
    pub fn ident(&mut self) -> Option<&'a str> {
        self.skip_ws();
        let start = self.pos;
        match self.peek() {
            Some(c) if c.is_ascii_alphabetic() || c == b'_' || c == b'$' || c == b'#' => {
                self.pos += 1
            }
            _ => return None,
        }
        while let Some(c) = self.peek() {
            if c.is_ascii_alphanumeric() || c == b'_' || c == b'$' || c == b'.' {
                self.pos += 1;
            } else {
                break;
            }
        }
        std::str::from_utf8(&self.file.bytes[start..self.pos]).ok()
    }

    /// A decimal number (`-12`, `+1.5`, `.5`, `3.`, `1.2E-3`), after whitespace.
    ///
    /// # Errors
    /// Something that starts like a number but is not one (`1.2.3`, `-`, `1e`), or no number.
    pub fn number(&mut self) -> Result<NumberField> {
        self.skip_ws();
        let start = self.pos;
        let bytes = &self.file.bytes;
        let mut i = self.pos;
        if i < self.end && (bytes[i] == b'-' || bytes[i] == b'+') {
            i += 1;
        }
        let int_start = i;
        while i < self.end && bytes[i].is_ascii_digit() {
            i += 1;
        }
        let mut digits = i - int_start;
        let mut decimals = 0u16;
        if i < self.end && bytes[i] == b'.' {
            i += 1;
            let f = i;
            while i < self.end && bytes[i].is_ascii_digit() {
                i += 1;
            }
            decimals = u16::try_from(i - f).unwrap_or(u16::MAX);
            digits += i - f;
        }
        if digits == 0 {
            return Err(self.error("expected a number"));
        }
        if i < self.end && (bytes[i] == b'e' || bytes[i] == b'E') {
            let mut j = i + 1;
            if j < self.end && (bytes[j] == b'-' || bytes[j] == b'+') {
                j += 1;
            }
            let ds = j;
            while j < self.end && bytes[j].is_ascii_digit() {
                j += 1;
            }
            if j == ds {
                self.pos = i;
                return Err(self.error("malformed number: exponent without digits"));
            }
            // An exponent: the printed precision is counted from the mantissa's decimals
            // minus the exponent, at least 0.
            let exp: i32 = std::str::from_utf8(&bytes[i + 1..j])
                .ok()
                .and_then(|s| s.parse().ok())
                .unwrap_or(0);
            decimals = (decimals as i32 - exp).clamp(0, 12) as u16;
            i = j;
        }
        if i < self.end
            && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'.' || bytes[i] == b'_')
        {
            self.pos = i;
            return Err(self.error(format!(
                "malformed number '{}'",
                String::from_utf8_lossy(&bytes[start..=i])
            )));
        }
        let text =
            std::str::from_utf8(&bytes[start..i]).map_err(|_| self.error("malformed number"))?;
        let value: f64 = text
            .parse()
            .map_err(|_| self.error(format!("malformed number '{text}'")))?;
        if !value.is_finite() {
            return Err(self.error(format!("number '{text}' is out of range")));
        }
        self.pos = i;
        Ok(NumberField {
            span: self.file.span(self.index, start, i),
            value,
            decimals,
        })
    }
}

/// Whether `text` starts with `word` as a whole word, ignoring ASCII case.
pub fn starts_with_word(text: &[u8], word: &str) -> bool {
    text.len() >= word.len()
        && text[..word.len()].eq_ignore_ascii_case(word.as_bytes())
        && text
            .get(word.len())
            .is_none_or(|c| !(c.is_ascii_alphanumeric() || *c == b'_'))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn num(s: &str) -> Result<NumberField> {
        let f = SourceFile::new("t", s.as_bytes().to_vec());
        let mut c = Cursor::new(&f, 0, 0, s.len());
        c.number()
    }

    #[test]
    fn numbers_keep_their_precision() {
        let n = num("  -12.500,").unwrap();
        assert_eq!(
            (n.value, n.decimals, n.span.col_start(), n.span.col_end()),
            (-12.5, 3, 3, 10)
        );
        assert_eq!(num("3.").unwrap().decimals, 0);
        assert_eq!(num(".25").unwrap().value, 0.25);
        assert_eq!(num("1.5E-3").unwrap().decimals, 4);
    }

    #[test]
    fn malformed_numbers_name_the_column() {
        let e = num("1.2.3").unwrap_err().to_string();
        assert!(e.starts_with("t:1:4: malformed number"), "{e}");
        assert!(num("-").is_err());
        assert!(num("1e").is_err());
        assert!(
            num("1e999")
                .unwrap_err()
                .to_string()
                .contains("out of range")
        );
    }
}
