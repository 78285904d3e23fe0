//! Line splitting and token parsing shared by the text readers (OBJ, OFF, ascii PLY and STL).
//!
//! Everything works on bytes: files may contain non-UTF-8 bytes in comments or names, and only
//! the tokens that are parsed as numbers need to be ASCII.

use super::{Format, ReadError};

/// Lines of a byte buffer, split at `\n`, with a trailing `\r` removed, numbered from 1.
pub(crate) struct Lines<'a> {
    rest: &'a [u8],
    consumed: usize,
    next_number: usize,
}

impl<'a> Lines<'a> {
    /// The lines of `bytes`.
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Self {
            rest: bytes,
            consumed: 0,
            next_number: 1,
        }
    }

    /// Number of bytes before the next line (the start of binary data after a header).
    pub(crate) fn offset(&self) -> usize {
        self.consumed
    }

    /// The 1-based number the next line would have (used to say where input ran out).
    pub(crate) fn next_number(&self) -> usize {
        self.next_number
    }

    /// The next line with a token, with comments from `#` removed if `strip_comments`.
    pub(crate) fn next_content_line(&mut self, strip_comments: bool) -> Option<(usize, &'a [u8])> {
        self.by_ref()
            .map(|(n, line)| {
                (
                    n,
                    if strip_comments {
                        strip_comment(line)
                    } else {
                        line
                    },
                )
            })
            .find(|(_, content)| !is_blank(content))
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = (usize, &'a [u8]);

    fn next(&mut self) -> Option<Self::Item> {
        if self.rest.is_empty() {
            return None;
        }
        let (line, rest) = match self.rest.iter().position(|&b| b == b'\n') {
            Some(end) => (&self.rest[..end], &self.rest[end + 1..]),
            None => (self.rest, &[][..]),
        };
        self.consumed += self.rest.len() - rest.len();
        self.rest = rest;
        let number = self.next_number;
        self.next_number += 1;
        Some((number, line.strip_suffix(b"\r").unwrap_or(line)))
    }
}

/// `line` up to (not including) the first `#`.
pub(crate) fn strip_comment(line: &[u8]) -> &[u8] {
    match line.iter().position(|&b| b == b'#') {
        Some(hash) => &line[..hash],
        None => line,
    }
}

/// The whitespace-separated tokens of `line`.
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
}

/// True if the input has no non-whitespace byte.
pub(crate) fn is_blank(bytes: &[u8]) -> bool {
    bytes.iter().all(|b| b.is_ascii_whitespace())
}

/// A token for an error message: escaped, at most 40 characters.
pub(crate) fn show(token: &[u8]) -> String {
    const MAX: usize = 40;
    let text = String::from_utf8_lossy(token);
    let escaped: String = text.escape_debug().take(MAX).collect();
    if text.escape_debug().nth(MAX).is_some() {
        format!("{escaped}…")
    } else {
        escaped
    }
}

/// Parses a number token, naming `what` in the error.
fn parse<T: std::str::FromStr>(
    token: &[u8],
    what: &str,
    format: Format,
    line: usize,
) -> Result<T, ReadError> {
    std::str::from_utf8(token)
        .ok()
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| ReadError::Syntax {
            format,
            line,
            message: format!("expected {what}, found `{}`", show(token)),
        })
}

/// Parses a floating-point token (`nan` and `inf` parse; callers reject them with a location).
pub(crate) fn parse_f64(
    token: &[u8],
    what: &str,
    format: Format,
    line: usize,
) -> Result<f64, ReadError> {
    parse(token, what, format, line)
}

/// Parses a signed integer token.
pub(crate) fn parse_i64(
    token: &[u8],
    what: &str,
    format: Format,
    line: usize,
) -> Result<i64, ReadError> {
    parse(token, what, format, line)
}

/// Parses a non-negative integer token.
pub(crate) fn parse_u64(
    token: &[u8],
    what: &str,
    format: Format,
    line: usize,
) -> Result<u64, ReadError> {
    parse(token, what, format, line)
}

/// Takes the next token or reports that `what` is missing on `line`.
pub(crate) fn expect_token<'a>(
    tokens: &mut impl Iterator<Item = &'a [u8]>,
    what: &str,
    format: Format,
    line: usize,
) -> Result<&'a [u8], ReadError> {
    tokens.next().ok_or_else(|| ReadError::Syntax {
        format,
        line,
        message: format!("missing {what}"),
    })
}

/// Parses the next three tokens as a position.
pub(crate) fn parse_position<'a>(
    tokens: &mut impl Iterator<Item = &'a [u8]>,
    format: Format,
    line: usize,
) -> Result<[f64; 3], ReadError> {
    let mut position = [0.0; 3];
    for (c, name) in position.iter_mut().zip(["x", "y", "z"]) {
        let token = expect_token(tokens, &format!("coordinate {name}"), format, line)?;
        *c = parse_f64(token, &format!("coordinate {name}"), format, line)?;
    }
    Ok(position)
}
