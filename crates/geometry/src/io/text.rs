//! A whitespace tokenizer over text bytes that knows the line of every token, shared by the
//! text readers (OFF, PLY ASCII, STL ASCII, VTK, MEDIT) so every parse error names its line.

use crate::error::{GeometryError, Location, Result};

/// Tokens of a text file, with `#`-comments optionally skipped.
pub struct Tokens<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
    format: &'static str,
    comments: bool,
}

impl<'a> Tokens<'a> {
    /// Tokens of `bytes`; `comments` skips from `#` to the end of the line.
    pub fn new(bytes: &'a [u8], format: &'static str, comments: bool) -> Self {
        Tokens { bytes, pos: 0, line: 1, format, comments }
    }

    /// The current 1-based line (of the next token after [`Tokens::skip_space`]).
    pub fn line(&self) -> usize {
        self.line
    }

    /// Byte offset of the cursor.
    pub fn offset(&self) -> usize {
        self.pos
    }

    /// The bytes after the cursor (e.g. a binary body after a text header).
    pub fn rest(&self) -> &'a [u8] {
        &self.bytes[self.pos..]
    }

    /// A parse error at the current line.
    pub fn error(&self, message: impl Into<String>) -> GeometryError {
        GeometryError::parse(self.format, Location::Line(self.line), message)
    }

    fn skip_space(&mut self) {
        while self.pos < self.bytes.len() {
            let c = self.bytes[self.pos];
            if c == b'\n' {
                self.line += 1;
                self.pos += 1;
            } else if c.is_ascii_whitespace() {
                self.pos += 1;
            } else if self.comments && c == b'#' {
                while self.pos < self.bytes.len() && self.bytes[self.pos] != b'\n' {
                    self.pos += 1;
                }
            } else {
                break;
            }
        }
    }

    /// The next token, or `None` at the end of the input.
    pub fn next_token(&mut self) -> Option<&'a str> {
        self.skip_space();
        let start = self.pos;
        while self.pos < self.bytes.len() && !self.bytes[self.pos].is_ascii_whitespace() {
            if self.comments && self.bytes[self.pos] == b'#' {
                break;
            }
            self.pos += 1;
        }
        if start == self.pos {
            None
        } else {
            // Invalid UTF-8 becomes a token that no number parser accepts.
            Some(std::str::from_utf8(&self.bytes[start..self.pos]).unwrap_or("\u{fffd}"))
        }
    }

    /// The next token, or an error saying what was expected.
    pub fn expect_token(&mut self, what: &str) -> Result<&'a str> {
        match self.next_token() {
            Some(t) => Ok(t),
            None => Err(self.error(format!("unexpected end of file, expected {what}"))),
        }
    }

    /// The next token as a number of type `T`.
    pub fn parse<T: std::str::FromStr>(&mut self, what: &str) -> Result<T> {
        let t = self.expect_token(what)?;
        t.parse::<T>().map_err(|_| self.error(format!("expected {what}, found '{}'", truncate(t))))
    }

    /// The next token as a finite-or-not f64 (NaN/inf are accepted here and rejected by
    /// validation, which names the vertex).
    pub fn parse_f64(&mut self, what: &str) -> Result<f64> {
        self.parse::<f64>(what)
    }

    /// Rest of the current line (without the newline), advancing past it.
    pub fn rest_of_line(&mut self) -> &'a str {
        let start = self.pos;
        while self.pos < self.bytes.len() && self.bytes[self.pos] != b'\n' {
            self.pos += 1;
        }
        let s = std::str::from_utf8(&self.bytes[start..self.pos]).unwrap_or("");
        if self.pos < self.bytes.len() {
            self.pos += 1;
            self.line += 1;
        }
        s.trim_end_matches('\r')
    }

    /// True once only whitespace (and comments) remain.
    pub fn at_end(&mut self) -> bool {
        self.skip_space();
        self.pos >= self.bytes.len()
    }
}

/// A token shortened for an error message.
pub fn truncate(t: &str) -> String {
    if t.chars().count() > 24 { format!("{}…", t.chars().take(24).collect::<String>()) } else { t.to_string() }
}
